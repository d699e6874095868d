/* 6-DoF L-SLAM, the bounded `lslam` and the exact `lslam-exact` (internal3.h; docs/algorithm.md
 * section 10): per particle the sampled rotation R and one dense linear Kalman filter over
 * [p, theta of each active slot] (densekf.h with D = 3, the planar filter's code); in the bounded
 * variant the active set of active.h (the planar filter's too), the other landmarks frozen in the
 * table with their marginals. The rotation is drawn from the motion model (eq. 33) or, with the
 * rotation proposal, at each scan from a proposal that includes the scan. Cost per particle and
 * scan: O(m (L + n^2)), n = 3 + 3 K. */
#include <string.h>

#include "active.h"
#include "dkf_draw.h"
#include "dkf_eta.h"
#include "internal3.h"
#include "lslam/model3.h"

/* ---- the active set (active.h) ------------------------------------------------------------- */

/* the 6-DoF record's active-set fields */
static const lslam_lm_layout_t k_layout = {
    sizeof(lslam3_landmark_t),          offsetof(lslam3_landmark_t, m),         offsetof(lslam3_landmark_t, P),
    offsetof(lslam3_landmark_t, Pdep),  offsetof(lslam3_landmark_t, last_seen), offsetof(lslam3_landmark_t, slot),
};

static lslam_aset_t aset(lslam3_filter_t *f, lslam3_particle_t *pt)
{
    const lslam_aset_t s = {pt->x,     pt->P, DIM3, &pt->n_active, pt->slot_lm, (unsigned char *)pt->lm,
                            &k_layout, &f->cnt.frozen, &f->cnt.reentered};
    return s;
}

static int bounded(const lslam3_filter_t *f)
{
    return f->prm.kind == LSLAM_FILTER_LSLAM;
}

/* the bounded variant's active_slots, the exact one's every slot */
static uint16_t slot_cap(const lslam3_filter_t *f)
{
    return bounded(f) ? f->prm.active_slots : (uint16_t)LSLAM3_MAX_ACTIVE;
}

/* a free slot, in the bounded variant by freezing the least recently seen landmark not seen in
 * this scan when the active set is full; LSLAM_NONE when there is none */
static uint16_t slot_get(lslam3_filter_t *f, lslam3_particle_t *pt)
{
    const lslam_aset_t s = aset(f, pt);
    return lslam_aset_get(&s, 3, slot_cap(f), f->scan, bounded(f), NULL);
}

/* frozen landmark l, observed by k, back into the dense filter by covariance intersection
 * (active.h: split or plain by ci_split); the rotation proposal's deviation is on the active side
 * and is scaled with it. -1 when no slot is free. O(n^2) */
static int dense_reenter(lslam3_filter_t *f, lslam3_particle_t *pt, uint16_t k, uint16_t l)
{
    const lslam3_params_t *prm = &f->prm;
    const lslam_aset_t s = aset(f, pt);
    float w = 1.0f;
    const int r = lslam_aset_reenter(&s, 3, l, f->Q[k], slot_cap(f), f->scan, bounded(f), NULL, prm->ci_split != 0u,
                                     prm->ci_w_min, prm->ci_w_max, &w);
    if (r == 1) {
        for (int q = 0; q < 9; q++) {
            pt->Cpe[q] /= w;
            if (q < 6) {
                pt->Seta[q] /= w;
            }
        }
    }
    return r < 0 ? -1 : 0;
}

/* landmark l out of the dense filter (a deletion: marginalised out) */
static void dense_release(lslam3_filter_t *f, lslam3_particle_t *pt, uint16_t l)
{
    const lslam_aset_t s = aset(f, pt);
    lslam_aset_release(&s, 3, l);
}

/* a new landmark l theta = m from observation k: into a slot, correlated with the robot; in the
 * bounded variant with no slot, frozen with its marginal; the exact one refuses (no room) */
static int dense_start(lslam3_filter_t *f, lslam3_particle_t *pt, uint16_t l, const float m[3], uint16_t k)
{
    if (slot_get(f, pt) != LSLAM_NONE) {
        const lslam_aset_t s = aset(f, pt);
        lslam_aset_append(&s, 3, l, m, f->Q[k], 1);
        return 0;
    }
    if (!bounded(f)) {
        return -1;
    }
    float Pdep[6];
    lslam3_block(pt->P, 0u, Pdep);
    lslam3_record(f, pt, l, m, Pdep, k);
    return 0;
}

/* ---- motion ------------------------------------------------------------------------------------ */

/* L-SLAM with the rotation proposal: the rotation's mean with the measured rates, its deviation
 * a Gaussian (Seta) correlated with the position (Cpe); the position's block of the dense filter
 * gains what the deviation turns into (its cross-covariances with the landmarks do not move: the
 * deviation is independent of them until the scan) */
static void motion_prop(lslam3_filter_t *f, lslam3_particle_t *pt, float dt)
{
    float S[6][6];
    for (int c = 0; c < 3; c++) {
        for (int d = 0; d < 3; d++) {
            S[c][d] = lslam_dkf_get(pt->P, DIM3, (uint32_t)c, (uint32_t)d);
            S[c][3 + d] = pt->Cpe[3 * c + d];
            S[3 + d][c] = pt->Cpe[3 * c + d];
            S[3 + c][3 + d] = pt->Seta[c <= d ? lslam_sym_index(3, c, d) : lslam_sym_index(3, d, c)];
        }
    }
    lslam3_gauss_motion(f, pt, dt, S);
    for (int c = 0; c < 3; c++) {
        for (int d = 0; d < 3; d++) {
            pt->Cpe[3 * c + d] = S[c][3 + d];
        }
        for (int d = c; d < 3; d++) {
            LSLAM_DKF(pt->P, DIM3, c, d) = S[c][d];
            pt->Seta[lslam_sym_index(3, c, d)] = S[3 + c][3 + d];
        }
    }
}

/* one particle over dt with the held control: with the rotation proposal the pose Gaussian of
 * the measured controls (motion_prop); else the rates drawn (eq. 33), the rotation turned by them
 * and the translation kept in the dense filter as mean and covariance */
static void dense_motion(lslam3_filter_t *f, lslam3_particle_t *pt, float dt)
{
    if (f->prm.rotation_proposal != 0u) {
        motion_prop(f, pt, dt);
        return;
    }
    float Q[6];
    float w[3];
    lslam3_sampled_step(f, pt, dt, Q, w);
    for (int c = 0; c < 3; c++) {
        for (int d = c; d < 3; d++) {
            const float q = Q[lslam_sym_index(3, c, d)];
            LSLAM_DKF(pt->P, DIM3, c, d) += q;
        }
    }
    lslam3_turn(f, pt->R, w, dt);
}

/* ---- a scan ---------------------------------------------------------------------------------- */

/* sampled association, first the marginal (S, y: d2 for the gate and the new-landmark test, and
 * ll): 1 when S is not positive definite (invalid), 0 when the pair is no candidate (d2 beyond
 * the gate: its ll is not used, nothing more to compute), 2 for a candidate */
static int drawn_marginal(const lslam3_filter_t *f, const float S[6], const float y[3], float *d2, float *ll)
{
    if (gauss3_eval(S, y, d2, ll) != 0) {
        return 1;
    }
    return *d2 < f->prm.gate_chi2 ? 2 : 0;
}

/* a candidate's ll given the drawn robot position (y + shift, cov + Q_k + Sx: the ranking),
 * unless that covariance is not positive definite (float rounding of the conditioning: the
 * marginal ll kept) */
static void drawn_rank(const lslam3_filter_t *f, uint16_t k, const float y[3], const float shift[3], const float cov[6],
                       const float *Sx, float *ll)
{
    float Sc[6];
    float yc[3];
    for (int q = 0; q < 6; q++) {
        Sc[q] = cov[q] + f->Q[k][q] + (Sx != NULL ? Sx[q] : 0.0f);
    }
    for (int c = 0; c < 3; c++) {
        yc[c] = y[c] + shift[c];
    }
    float d2c;
    float llc;
    if (gauss3_eval(Sc, yc, &d2c, &llc) == 0) {
        *ll = llc;
    }
}

/* the rotation proposal's part of observation k's z = theta - p + J eta given the robot: Cx =
 * Cov(J eta, p) = J Cpe^T, and its own variance Sx = J Seta J^T */
static void eta_given_robot(const lslam3_filter_t *f, const lslam3_particle_t *pt, uint16_t k, float Cx[9], float Sx[6])
{
    const float *J = f->Jeta[k];
    for (size_t c = 0; c < 3u; c++) {
        for (size_t d = 0; d < 3u; d++) {
            float v = 0.0f;
            for (size_t q = 0; q < 3u; q++) {
                v += J[3u * c + q] * pt->Cpe[3u * d + q];
            }
            Cx[3u * c + d] = v;
        }
    }
    sym3_sandwich(J, pt->Seta, Sx);
}

/* observation k against landmark l: Mahalanobis^2 and log-likelihood of the innovation
 * y = z - (theta - p); in the dense filter S = P_tt - P_tp - P_pt + P_pp + Q, frozen
 * S = P_l + P_pp + Q (its correlation with the robot dropped when it was frozen), with the
 * rotation deviation's part (f->Seta_z) under the proposal. With `far` set (unknown association)
 * a pair certainly beyond far (d2 >= |y|^2 / trace S > far) is not evaluated: returns 1 as for an
 * invalid one; 0 = valid. O(1) */
static int dense_eval(const lslam3_filter_t *f, const lslam3_particle_t *pt, uint16_t k, uint16_t l, float far,
                      float *d2, float *ll)
{
    const float *P = pt->P;
    const lslam3_landmark_t *lm = &pt->lm[l];
    const float *Se = f->Seta_z[k];
    const int prop = f->prm.rotation_proposal != 0u;
    float y[3];
    float S[6] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    const float *rr[3]; /* the robot's rows: rr[c][j] = P(c, j), j >= c */
    for (int c = 0; c < 3; c++) {
        rr[c] = lslam_dkf_row_base(P, DIM3, (uint32_t)c);
    }
    if (lm->slot != LSLAM_NONE) {
        const uint16_t a = lslam3_slot_index(lm->slot);
        for (int c = 0; c < 3; c++) {
            y[c] = f->z[k][c] - (pt->x[a + c] - pt->x[c]);
        }
        const float *ra[3]; /* ra[c][j] = P(a + c, j), j >= a + c */
        for (int c = 0; c < 3; c++) {
            ra[c] = lslam_dkf_row_base(P, DIM3, a + (uint32_t)c);
        }
        if (far > 0.0f) {
            float tr = prop ? Se[0] + Se[3] + Se[5] : 0.0f;
            for (int c = 0; c < 3; c++) {
                tr += ra[c][a + c] - 2.0f * rr[c][a + c] + rr[c][c] + f->Q[k][lslam_sym_index(3, c, c)];
            }
            if (y[0] * y[0] + y[1] * y[1] + y[2] * y[2] > far * tr) {
                return 1;
            }
        }
        for (int c = 0; c < 3; c++) {
            for (int d = c; d < 3; d++) {
                const int q = lslam_sym_index(3, c, d);
                S[q] = ra[c][a + d] - rr[d][a + c] - rr[c][a + d] + rr[c][d] + f->Q[k][q] + (prop ? Se[q] : 0.0f);
            }
        }
        /* sampled association: -1 not drawn, else drawn_marginal's 1 / 0 / 2 */
        const int m = f->adraw.on != 0u ? drawn_marginal(f, S, y, d2, ll) : -1;
        if (m == 2) {
            /* a candidate, ranked by the likelihood given the drawn position */
            float Cx[9];
            float Sx[6];
            if (prop) {
                eta_given_robot(f, pt, k, Cx, Sx);
            }
            float shift[3];
            float Sc[6];
            lslam_dkf_given_robot(P, DIM3, 3, a, prop ? Cx : NULL, f->adraw.dp, f->adraw.w, f->adraw.Pi, shift, Sc);
            drawn_rank(f, k, y, shift, Sc, prop ? Sx : NULL, ll);
            return 0;
        }
        if (m >= 0) {
            return m; /* invalid, or no candidate: the marginal's d2 and ll are all it needs */
        }
    } else {
        for (int c = 0; c < 3; c++) {
            y[c] = f->z[k][c] - (lm->m[c] - pt->x[c]);
        }
        for (int c = 0; c < 3; c++) {
            for (int d = c; d < 3; d++) {
                const int q = lslam_sym_index(3, c, d);
                S[q] = lm->P[q] + rr[c][d] + f->Q[k][q] + (prop ? Se[q] : 0.0f);
            }
        }
        if (far > 0.0f && y[0] * y[0] + y[1] * y[1] + y[2] * y[2] > far * (S[0] + S[3] + S[5])) {
            return 1;
        }
        const int m = f->adraw.on != 0u && lslam_dkf_independent(3, lm->Pdep) ? drawn_marginal(f, S, y, d2, ll) : -1;
        if (m == 2) {
            /* frozen from a known pose: independent of the robot (only the deviation's part is
             * correlated with it); one whose correlation was dropped at freezing keeps its
             * marginal ll (how it moves with the drawn position is unknown) */
            float Cx[9] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
            float Sx[6];
            if (prop) {
                eta_given_robot(f, pt, k, Cx, Sx);
            }
            float shift[3];
            float Sc[6];
            lslam_dkf_given_robot_c(3, Cx, lm->P, f->adraw.dp, f->adraw.w, f->adraw.Pi, shift, Sc);
            drawn_rank(f, k, y, shift, Sc, prop ? Sx : NULL, ll);
            return 0;
        }
        if (m >= 0) {
            return m; /* invalid, or no candidate: the marginal's d2 and ll are all it needs */
        }
    }
    return gauss3_eval(S, y, d2, ll);
}

/* the joint compatibility test's terms (assoc_core.h lslam_joint_t) for one particle: the
 * innovation y = z - (theta - p) of a pair, and the covariance of two pairs' innovations - for
 * landmarks in the dense filter from its covariance (P_t1t2 - P_t1p - P_pt2 + P_pp), a frozen one
 * independent of the robot and of the others (as dense_eval has it), an observation's noise where
 * the two share it, the rotation deviation's part under the proposal (J1 Seta J2^T - Cpe J2^T -
 * J1 Cpe^T); a pair with itself: its S as dense_eval has it */
void lslam3_dense_joint_innov(const lslam3_filter_t *f, const lslam3_particle_t *pt, uint16_t k, uint16_t l,
                              float y[3])
{
    const lslam3_landmark_t *lm = &pt->lm[l];
    for (uint32_t q = 0; q < 3u; q++) {
        const float t = lm->slot != LSLAM_NONE ? pt->x[lslam3_slot_index(lm->slot) + q] : lm->m[q];
        y[q] = f->z[k][q] - (t - pt->x[q]);
    }
}

void lslam3_dense_joint_cov(const lslam3_filter_t *f, const lslam3_particle_t *pt, uint16_t k1, uint16_t l1,
                            uint16_t k2, uint16_t l2, float C[9])
{
    const float *P = pt->P;
    const int prop = f->prm.rotation_proposal != 0u;
    const uint16_t s1 = pt->lm[l1].slot;
    const uint16_t s2 = pt->lm[l2].slot;
    const uint32_t a1 = s1 != LSLAM_NONE ? lslam3_slot_index(s1) : 0u;
    const uint32_t a2 = s2 != LSLAM_NONE ? lslam3_slot_index(s2) : 0u;
    const float *J1 = f->Jeta[k1];
    const float *J2 = f->Jeta[k2];
    for (uint32_t c = 0; c < 3u; c++) {
        for (uint32_t d = 0; d < 3u; d++) {
            float v = lslam_dkf_get(P, DIM3, c, d);
            if (s1 != LSLAM_NONE) {
                v -= lslam_dkf_get(P, DIM3, a1 + c, d);
            }
            if (s2 != LSLAM_NONE) {
                v -= lslam_dkf_get(P, DIM3, c, a2 + d);
            }
            if (s1 != LSLAM_NONE && s2 != LSLAM_NONE) {
                v += lslam_dkf_get(P, DIM3, a1 + c, a2 + d);
            }
            const int q = c <= d ? lslam_sym_index(3, (int)c, (int)d) : lslam_sym_index(3, (int)d, (int)c);
            if (k1 == k2) {
                v += f->Q[k1][q]; /* one observation's noise */
            }
            if (l1 == l2 && s1 == LSLAM_NONE) {
                v += pt->lm[l1].P[q]; /* a frozen landmark's own covariance */
            }
            if (prop) {
                for (uint32_t i = 0; i < 3u; i++) {
                    for (uint32_t j = 0; j < 3u; j++) {
                        const int e = i <= j ? lslam_sym_index(3, (int)i, (int)j) : lslam_sym_index(3, (int)j, (int)i);
                        v += J1[3u * c + i] * pt->Seta[e] * J2[3u * d + j];
                    }
                    v -= pt->Cpe[3u * c + i] * J2[3u * d + i] + J1[3u * c + i] * pt->Cpe[3u * d + i];
                }
            }
            C[3u * c + d] = v;
        }
    }
}

typedef struct {
    const lslam3_filter_t *f;
    const lslam3_particle_t *pt;
} jc_ctx_t;

static void jc_innov(void *ctx, uint16_t k, uint16_t l, float *y)
{
    const jc_ctx_t *c = ctx;
    lslam3_dense_joint_innov(c->f, c->pt, k, l, y);
}

static void jc_cov(void *ctx, uint16_t k1, uint16_t l1, uint16_t k2, uint16_t l2, float *C)
{
    const jc_ctx_t *c = ctx;
    lslam3_dense_joint_cov(c->f, c->pt, k1, l1, k2, l2, C);
}

/* L-SLAM's rotation proposal (the planar heading proposal in 3-D): the deviation eta of the
 * particle's rotation since the last scan (R_true = R exp([eta]x), N(0, Seta), correlated with the
 * position by Cpe) has a posterior given the matched observations z = theta - p + J eta
 * (J = [z]x R); the particle is weighed by their predictive density (eta marginalised), eta drawn
 * from that posterior (component by component, each conditioned on the ones drawn) and the filter
 * conditioned on it and updated, in the cheaper of two exact orders (densekf.h): eta drawn first
 * from the stacked innovation, or the dense filter augmented with it, updated and conditioned.
 * The rotation is then turned by eta and the scan's world-frame points redone at the drawn
 * rotation. Frozen landmarks matched re-enter first. -1 on a numeric fault. */
static int proposal_lslam(lslam3_filter_t *f, lslam3_particle_t *pt, float *logw, uint16_t n, uint16_t nm)
{
    lslam_assoc_t *as = &f->as;
    uint16_t used = 0;
    for (uint16_t i = 0; i < nm; i++) {
        const uint16_t k = as->mlist[i];
        const uint16_t l = as->match[k];
        if (pt->lm[l].slot == LSLAM_NONE && dense_reenter(f, pt, k, l) != 0) {
            f->cnt.dense_full++;
            as->decision[k] = LSLAM_DEC_IGNORE; /* weighs p0 below */
            continue;
        }
        as->mlist[used++] = k;
    }
    float Se[9];
    for (int c = 0; c < 3; c++) {
        for (int d = 0; d < 3; d++) {
            Se[3 * c + d] = pt->Seta[c <= d ? lslam_sym_index(3, c, d) : lslam_sym_index(3, d, c)];
        }
    }
    /* the matches' blocks, relative positions, noises and derivatives by the deviation (-[z]x R),
     * in the layout of the dense passes */
    for (uint16_t i = 0; i < used; i++) {
        const uint16_t k = as->mlist[i];
        f->ua[i] = lslam3_slot_index(pt->lm[as->match[k]].slot);
        for (int q = 0; q < 3; q++) {
            f->uz[3 * i + q] = f->z[k][q];
        }
        for (int q = 0; q < 6; q++) {
            f->uQ[6 * i + q] = f->Q[k][q];
        }
        for (int q = 0; q < 9; q++) {
            f->uJ[9 * i + q] = -f->Jeta[k][q];
        }
    }
    float eta[3] = {0.0f, 0.0f, 0.0f};
    if (lslam_dkf_eta_first(3, 3, used, lslam3_dim(pt))) {
        /* eta drawn first from the stacked innovation, the state then updated without it */
        f->cnt.eta_first++;
        float mu[3];
        float Sig[9];
        const float ll = lslam_dkf_eta_posterior(pt->x, pt->P, DIM3, 3, 3, Se, pt->Cpe, used, f->ua, f->uz, f->uQ, f->uJ,
                                                 f->W, mu, Sig);
        if (isnan(ll)) {
            return -1;
        }
        *logw += ll;
        lslam_dkf_eta_draw(3, mu, Sig, &f->rng, eta);
        lslam_dkf_eta_condition_prior(pt->x, pt->P, DIM3, 3, 3, Se, pt->Cpe, eta);
        for (size_t i = 0; i < used; i++) { /* the observations given the drawn deviation */
            for (size_t c = 0; c < 3; c++) {
                const float *Jc = &f->uJ[9 * i + 3 * c];
                f->uz[3 * i + c] += Jc[0] * eta[0] + Jc[1] * eta[1] + Jc[2] * eta[2];
            }
        }
        if (isnan(lslam_dkf_update_all(pt->x, pt->P, DIM3, lslam3_dim(pt), 3, used, f->ua, f->uz, f->uQ, NULL, 0, 0, f->M, f->G,
                                       DIM3, NULL, NULL))) {
            return -1;
        }
        f->cnt.updates += used;
    } else {
        /* the state augmented with eta, updated, then conditioned on the draw */
        const uint16_t e0 = lslam3_dim(pt);
        const uint16_t ne = (uint16_t)(e0 + 3u);
        lslam_dkf_eta_append(pt->x, pt->P, DIM3, e0, 3, 3, Se, pt->Cpe);
        const float ll = lslam_dkf_update_all(pt->x, pt->P, DIM3, ne, 3, used, f->ua, f->uz, f->uQ, f->uJ, 3, 1, f->M,
                                              f->G, DIM3, &f->rng, eta);
        if (isnan(ll)) {
            return -1;
        }
        *logw += ll;
        f->cnt.updates += used;
    }
    if (!(isfinite(eta[0]) && isfinite(eta[1]) && isfinite(eta[2]))) {
        return -1;
    }
    lslam_r3_rotate_body(pt->R, eta);
    memset(pt->Seta, 0, sizeof(pt->Seta));
    memset(pt->Cpe, 0, sizeof(pt->Cpe));
    lslam3_place_unexplained(f, pt, n); /* for the new landmarks and the ignored ones' p0 */
    return 0;
}

/* ---- the revisit registration's covariance (revisit3.c; docs/algorithm.md 10f) ------------- */

/* registered: the tolerance's size r2 as the common variance of the position and the young
 * slots (the shift's; the frozen young records got theirs in lslam3_revisit) */
static void revisit(lslam3_filter_t *f, lslam3_particle_t *pt, float *logw, uint16_t nm)
{
    uint32_t young_id;
    float r2;
    if (lslam3_revisit(f, pt, logw, nm, &young_id, &r2) == 0) {
        return;
    }
    for (uint16_t a = 0; a <= pt->n_active; a++) {
        const uint16_t ia = a == 0u ? 0u : lslam3_slot_index((uint16_t)(a - 1u));
        if (a > 0u && pt->lm[pt->slot_lm[a - 1u]].id < young_id) {
            continue;
        }
        for (uint16_t b = a; b <= pt->n_active; b++) {
            const uint16_t ib = b == 0u ? 0u : lslam3_slot_index((uint16_t)(b - 1u));
            if (b > 0u && pt->lm[pt->slot_lm[b - 1u]].id < young_id) {
                continue;
            }
            for (uint16_t c = 0; c < 3u; c++) {
                LSLAM_DKF(pt->P, DIM3, ia + c, ib + c) += r2;
            }
        }
    }
}

/* p0's noise: the relative position's */
static void dense_noise(const lslam3_filter_t *f, uint16_t k, float Rn[6])
{
    memcpy(Rn, f->Q[k], 6 * sizeof(float));
}

/* one particle's scan: the observations in the world at the particle's rotation, associated
 * (under sampled association ranked at a position drawn from the particle's filter); the matched
 * ones update the dense filter - with the rotation proposal jointly with the rotation's
 * deviation drawn from its posterior, else one by one in order of likelihood (a frozen one
 * re-entering first); the unexplained ones weigh p0 and the new ones start landmarks; in the
 * bounded variant with a window the landmarks unseen for active_window scans are then frozen */
static void dense_observe(lslam3_filter_t *f, lslam3_particle_t *pt, float *logw, uint16_t n)
{
    const lslam3_params_t *prm = &f->prm;
    const int prop = prm->rotation_proposal != 0u;
    lslam3_place(f, pt, n, prop);
    f->adraw.on = (uint8_t)(prm->sampled_association != 0u && prm->known_association == 0u &&
                            lslam_dkf_draw_robot(pt->P, DIM3, 3, &f->rng, f->adraw.dp, f->adraw.w, f->adraw.Pi) == 0);
    const int joint = prm->joint_compat != 0u && prm->known_association == 0u;
    jc_ctx_t jcc = {f, pt};
    const lslam_joint_t jc = {jc_innov,         jc_cov,
                              &jcc,             3u,
                              prm->joint_compat, LSLAM_JOINT_BUDGET,
                              joint ? lslam_joint_z(prm->gate_chi2, 3u) : 0.0f,
                              &f->cnt.joint_runs, &f->cnt.joint_unpaired, &f->cnt.joint_cut};
    const uint16_t nm = lslam3_associate(f, pt, n, dense_eval, joint ? &jc : NULL);
    f->adraw.on = 0u;
    revisit(f, pt, logw, nm);
    const lslam_assoc_t *as = &f->as;
    if (prop && proposal_lslam(f, pt, logw, n, nm) != 0) {
        memset(pt->Seta, 0, sizeof(pt->Seta));
        memset(pt->Cpe, 0, sizeof(pt->Cpe));
        lslam_pf_fault(logw, &f->cnt.numeric_faults);
        return;
    }
    for (uint16_t i = 0; i < nm && !prop; i++) {
        const uint16_t k = as->mlist[i];
        const uint16_t l = as->match[k];
        if (pt->lm[l].slot == LSLAM_NONE && dense_reenter(f, pt, k, l) != 0) {
            f->cnt.dense_full++; /* every slot holds a landmark seen in this scan */
            f->as.lmid[k] = LSLAM_ID_UNKNOWN;
            continue;
        }
        const float ll = lslam_dkf_update(pt->x, pt->P, DIM3, lslam3_dim(pt), 3, lslam3_slot_index(pt->lm[l].slot),
                                          f->z[k], f->Q[k], NULL, 0, f->M, f->G, DIM3);
        if (isnan(ll)) {
            lslam_pf_fault(logw, &f->cnt.numeric_faults);
            return;
        }
        *logw += ll;
        f->cnt.updates++;
    }
    lslam3_unexplained(f, pt, logw, n, dense_noise, dense_start);
    if (bounded(f) && prm->active_window > 0u) {
        const lslam_aset_t s = aset(f, pt);
        for (uint16_t u = pt->n_active; u-- > 0u;) {
            if (f->scan - pt->lm[pt->slot_lm[u]].last_seen >= prm->active_window) {
                lslam_aset_freeze(&s, 3, u);
            }
        }
    }
}

/* the dense filter's check (densekf.h): 0 is the floor, not the planar filter's 1e-12, since a
 * zero variance is legitimate here (the known start pose) */
static int dense_check(lslam3_filter_t *f, lslam3_particle_t *pt)
{
    return lslam_dkf_check(pt->x, pt->P, DIM3, lslam3_dim(pt), 0.0f, &f->cnt.psd_repairs);
}

static void dense_pos_cov(const lslam3_filter_t *f, const lslam3_particle_t *pt, float out[6])
{
    (void)f;
    lslam3_block(pt->P, 0u, out);
}

static void dense_pos_cov_set(lslam3_particle_t *pt, const float in[6])
{
    lslam3_block_set(pt->P, 0u, in);
}

/* the used part of the dense filter */
static void dense_copy_size(const lslam3_particle_t *pt, size_t *nx, size_t *nP)
{
    *nx = lslam3_dim(pt);
    *nP = lslam_dkf_rows_size(DIM3, lslam3_dim(pt));
}

const lslam3_variant_t lslam3_variant_lslam = {
    .motion = dense_motion,
    .observe = dense_observe,
    .check = dense_check,
    .pos_cov = dense_pos_cov,
    .pos_cov_set = dense_pos_cov_set,
    .copy_size = dense_copy_size,
    .release = dense_release,
};
const lslam3_variant_t lslam3_variant_lslam_exact = {
    .motion = dense_motion,
    .observe = dense_observe,
    .check = dense_check,
    .pos_cov = dense_pos_cov,
    .pos_cov_set = dense_pos_cov_set,
    .copy_size = dense_copy_size,
    .release = dense_release,
};
