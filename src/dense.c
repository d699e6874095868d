/* L-SLAM with one dense linear Kalman filter per particle (docs/algorithm.md, section 3):
 *   lslam-exact : x = [p, theta_1 .. theta_K] over every landmark (capacity LSLAM_MAX_ACTIVE);
 *   lslam       : x = [p, K_a active landmarks]; a landmark unseen for W scans (or the least
 *                 recently seen one when the slots are full) is frozen with its marginal; a
 *                 frozen landmark seen again re-enters by covariance intersection (CI).
 * Given the particle's sampled heading history every model is linear: prediction F = I,
 * x_p += dt v g(phi, s), P_pp += Q; measurement z = theta_j - p, H = [-I .. I ..].
 * Cost per observation: O(n^2) with n = 2 + 2 * (active landmarks); no allocation. */
#include <string.h>

#include "active.h"
#include "densekf.h"
#include "dkf_draw.h"
#include "dkf_eta.h"
#include "internal.h"

#define PIJ(pt, s, i, j) LSLAM_DKF((pt)->P, (s), (i), (j)) /* i <= j (densekf.h) */

static uint16_t dense_dim(const lslam_particle_t *pt)
{
    return (uint16_t)(2u + 2u * pt->n_active);
}

static uint16_t slot_capacity(const lslam_filter_t *f)
{
    return (uint16_t)((f->dense_stride - 2u) / 2u);
}

/* heading proposal, between scans: the heading is not sampled; its deviation eta from the
 * prediction with the measured controls is kept as a Gaussian jointly with p (an EKF over
 * [p, eta] for the interval: F = [[I, dt v dg/dphi], [0, 1]], noise [B; a^T] Sigma [B; a^T]^T),
 * integrated once for every particle (lslam_interval_t) and applied before a scan */
static int dense_pre_integrates(const lslam_params_t *prm)
{
    return prm->heading_proposal != 0u;
}

static void dense_gauss_get(const lslam_filter_t *f, const lslam_particle_t *pt, float pose[3], float P[3],
                            float h[3])
{
    const uint16_t st = f->dense_stride;
    pose[0] = pt->x[0];
    pose[1] = pt->x[1];
    pose[2] = pt->pose[2];
    P[0] = PIJ(pt, st, 0, 0);
    P[1] = PIJ(pt, st, 0, 1);
    P[2] = PIJ(pt, st, 1, 1);
    for (int i = 0; i < 3; i++) {
        h[i] = pt->hp[i];
    }
}

static void dense_gauss_set(lslam_filter_t *f, lslam_particle_t *pt, const float pose[3], const float P[3],
                            const float h[3])
{
    const uint16_t st = f->dense_stride;
    PIJ(pt, st, 0, 0) = P[0];
    PIJ(pt, st, 0, 1) = P[1];
    PIJ(pt, st, 1, 1) = P[2];
    pt->x[0] = pose[0];
    pt->x[1] = pose[1];
    for (int i = 0; i < 3; i++) {
        pt->pose[i] = pose[i];
        pt->hp[i] = h[i];
    }
}

/* a motion step of the heading drawn from the motion model (the paper's proposal) or given */
static void dense_motion(lslam_filter_t *f, lslam_particle_t *pt, float dt, const float *phi_given)
{
    float u[2];
    float Q[3];
    const float dphi = lslam_heading_motion(&f->prm, &f->rng, pt->pose[2], dt, f->v_mps, f->u1, phi_given,
                                            u, Q);
    const uint16_t st = f->dense_stride;
    lslam_motion_add(pt->x, &PIJ(pt, st, 0, 0), &PIJ(pt, st, 0, 1), &PIJ(pt, st, 1, 1), u, Q);
    pt->pose[0] = pt->x[0];
    pt->pose[1] = pt->x[1];
    pt->pose[2] = wrap_pi(pt->pose[2] + dphi);
}

/* S and innovation of observation k against landmark l (active or frozen) */
static void dense_innov(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k, uint16_t l,
                       float y[2], float S[3])
{
    const lslam_scratch_t *sc = &f->scratch;
    const uint16_t st = f->dense_stride;
    const lslam_landmark_t *lm = &pt->lm[l];
    if (lm->slot != LSLAM_NONE) {
        const uint16_t a = (uint16_t)(2u + 2u * lm->slot);
        y[0] = sc->z[k][0] - (pt->x[a] - pt->x[0]);
        y[1] = sc->z[k][1] - (pt->x[a + 1u] - pt->x[1]);
        S[0] = PIJ(pt, st, a, a) - 2.0f * PIJ(pt, st, 0, a) + PIJ(pt, st, 0, 0) + sc->Q[k][0];
        S[1] = PIJ(pt, st, a, a + 1u) - PIJ(pt, st, 1, a) - PIJ(pt, st, 0, a + 1u) + PIJ(pt, st, 0, 1) +
               sc->Q[k][1];
        S[2] = PIJ(pt, st, a + 1u, a + 1u) - 2.0f * PIJ(pt, st, 1, a + 1u) + PIJ(pt, st, 1, 1) + sc->Q[k][2];
    } else {
        y[0] = sc->z[k][0] - (lm->m[0] - pt->x[0]);
        y[1] = sc->z[k][1] - (lm->m[1] - pt->x[1]);
        S[0] = lm->P[0] + PIJ(pt, st, 0, 0) + sc->Q[k][0];
        S[1] = lm->P[1] + PIJ(pt, st, 0, 1) + sc->Q[k][1];
        S[2] = lm->P[2] + PIJ(pt, st, 1, 1) + sc->Q[k][2];
    }
}

/* the heading deviation's part of the covariance of two observations' innovations: eta enters
 * as theta - p - J eta = R(phi) z, J = dR/dphi z = (-z_y, z_x), eta ~ N(0, h0) correlated with
 * the position by (h1, h2): C[2a + b] = h0 J1[a] J2[b] + h[1 + a] J2[b] + J1[a] h[1 + b] */
static void eta_part(const lslam_scratch_t *sc, const lslam_particle_t *pt, uint16_t k1, uint16_t k2, float C[4])
{
    const float J1[2] = {-sc->z[k1][1], sc->z[k1][0]};
    const float J2[2] = {-sc->z[k2][1], sc->z[k2][0]};
    const float *h = pt->hp;
    for (int a = 0; a < 2; a++) {
        for (int b = 0; b < 2; b++) {
            C[2 * a + b] = h[0] * J1[a] * J2[b] + h[1 + a] * J2[b] + J1[a] * h[1 + b];
        }
    }
}

static int dense_eval(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k, uint16_t l,
                      float *d2, float *ll)
{
    const lslam_scratch_t *sc = &f->scratch;
    float y[2];
    float S[3];
    dense_innov(f, pt, k, l, y, S);
    const int prop = f->prm.heading_proposal != 0u;
    const float J[2] = {-sc->z[k][1], sc->z[k][0]};
    if (prop) {
        float dS[4];
        eta_part(sc, pt, k, k, dS);
        S[0] += dS[0];
        S[1] += dS[1];
        S[2] += dS[3];
    }
    if (gauss2_eval(S, y[0], y[1], d2, ll) != 0) {
        return 1;
    }
    if (sc->adraw.on != 0u && *d2 < f->prm.gate_chi2) {
        /* sampled association: a candidate (within the gate of the marginal's d2) ranked by the
         * likelihood given the drawn position (densekf.h). z = theta - p - J eta: the deviation's
         * part is correlated with the robot, Cov(-J eta, p) = -J h^T, its own variance h0 J J^T.
         * A frozen landmark mapped from a known pose is independent of the robot; one whose
         * correlation was dropped at freezing keeps its marginal ll (how it moves with the drawn
         * position is unknown), as does a pair whose conditional covariance rounding left not
         * positive definite */
        const lslam_landmark_t *lm = &pt->lm[l];
        float Cx[4] = {0.0f, 0.0f, 0.0f, 0.0f};
        for (int c = 0; c < 2 && prop; c++) {
            for (int d = 0; d < 2; d++) {
                Cx[2 * c + d] = -J[c] * pt->hp[1 + d];
            }
        }
        float shift[2];
        float cov[3];
        if (lm->slot != LSLAM_NONE) {
            lslam_dkf_given_robot(pt->P, f->dense_stride, 2, (uint16_t)(2u + 2u * lm->slot), prop ? Cx : NULL,
                                  sc->adraw.dp, sc->adraw.w, sc->adraw.Pi, shift, cov);
        } else if (!lslam_dkf_independent(2, lm->Pdep)) {
            return 0;
        } else {
            lslam_dkf_given_robot_c(2, Cx, lm->P, sc->adraw.dp, sc->adraw.w, sc->adraw.Pi, shift, cov);
        }
        const float h0 = prop ? pt->hp[0] : 0.0f;
        cov[0] += sc->Q[k][0] + h0 * J[0] * J[0];
        cov[1] += sc->Q[k][1] + h0 * J[0] * J[1];
        cov[2] += sc->Q[k][2] + h0 * J[1] * J[1];
        float d2c;
        float llc;
        if (gauss2_eval(cov, y[0] + shift[0], y[1] + shift[1], &d2c, &llc) == 0) {
            *ll = llc;
        }
    }
    return 0;
}

/* the joint compatibility test's terms (assoc_core.h lslam_joint_t) for one particle: the
 * innovation of a pair, and the covariance of two pairs' innovations - for landmarks in the dense
 * filter from its covariance (P_t1t2 - P_t1p - P_pt2 + P_pp), a frozen one independent of the
 * robot and of the others (as dense_innov has it), an observation's noise where the two share
 * it, the heading deviation's part under the proposal; a pair with itself: its S as dense_eval
 * has it */
void lslam_dense_joint_innov(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k, uint16_t l, float y[2])
{
    float S[3];
    dense_innov(f, pt, k, l, y, S);
}

void lslam_dense_joint_cov(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k1, uint16_t l1, uint16_t k2,
                           uint16_t l2, float C[4])
{
    const uint16_t st = f->dense_stride;
    float e[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    if (f->prm.heading_proposal != 0u) {
        eta_part(&f->scratch, pt, k1, k2, e);
    }
    const uint16_t s1 = pt->lm[l1].slot;
    const uint16_t s2 = pt->lm[l2].slot;
    const uint32_t a1 = 2u + 2u * (uint32_t)s1;
    const uint32_t a2 = 2u + 2u * (uint32_t)s2;
    for (uint32_t a = 0; a < 2u; a++) {
        for (uint32_t b = 0; b < 2u; b++) {
            float v = lslam_dkf_get(pt->P, st, a, b);
            if (s1 != LSLAM_NONE) {
                v -= lslam_dkf_get(pt->P, st, a1 + a, b);
            }
            if (s2 != LSLAM_NONE) {
                v -= lslam_dkf_get(pt->P, st, a, a2 + b);
            }
            if (s1 != LSLAM_NONE && s2 != LSLAM_NONE) {
                v += lslam_dkf_get(pt->P, st, a1 + a, a2 + b);
            }
            const uint32_t q = a + b; /* packed {xx, xy, yy} */
            if (l1 == l2 && s1 == LSLAM_NONE) {
                v += pt->lm[l1].P[q]; /* a frozen landmark's own covariance */
            }
            if (k1 == k2) {
                v += f->scratch.Q[k1][q]; /* one observation's noise */
            }
            C[2u * a + b] = v + e[2u * a + b];
        }
    }
}

typedef struct {
    const lslam_filter_t *f;
    const lslam_particle_t *pt;
} jc_ctx_t;

static void jc_innov(void *ctx, uint16_t k, uint16_t l, float *y)
{
    const jc_ctx_t *c = ctx;
    lslam_dense_joint_innov(c->f, c->pt, k, l, y);
}

static void jc_cov(void *ctx, uint16_t k1, uint16_t l1, uint16_t k2, uint16_t l2, float *C)
{
    const jc_ctx_t *c = ctx;
    lslam_dense_joint_cov(c->f, c->pt, k1, l1, k2, l2, C);
}

/* observation k of the landmark in slot `slot` staged as the i-th update of a scan's dense passes
 * (densekf.h: lslam_dkf_update_all): its block, relative position, noise and, for the heading
 * proposal's deviation, its derivative J = dR/dphi z = (-z_y, z_x) (H = [-I .. I .. -J]) */
static void dense_stage(lslam_scratch_t *sc, uint16_t i, uint16_t k, uint16_t slot)
{
    const size_t i2 = 2u * (size_t)i;
    sc->ua[i] = (uint16_t)(2u + 2u * slot);
    sc->uz[i2] = sc->z[k][0];
    sc->uz[i2 + 1u] = sc->z[k][1];
    sc->uJ[i2] = -sc->z[k][1];
    sc->uJ[i2 + 1u] = sc->z[k][0];
    for (size_t q = 0; q < 3; q++) {
        sc->uQ[3u * (size_t)i + q] = sc->Q[k][q];
    }
}

/* the staged updates 0 .. *pending - 1 applied without the deviation (the state's own n), their
 * log-likelihoods added to *logw; -1 when an innovation covariance is not positive definite */
static int dense_flush(lslam_filter_t *f, lslam_particle_t *pt, uint16_t *pending, float *logw)
{
    lslam_scratch_t *sc = &f->scratch;
    const float ll = lslam_dkf_update_all(pt->x, pt->P, f->dense_stride, dense_dim(pt), 2, *pending, sc->ua, sc->uz,
                                          sc->uQ, NULL, 0, 0, sc->M, sc->G, LSLAM_DENSE_DIM, NULL, NULL);
    *pending = 0;
    if (isnan(ll)) {
        return -1;
    }
    *logw += ll;
    return 0;
}

/* the planar record's active-set fields (active.h) */
static const lslam_lm_layout_t k_layout = {
    sizeof(lslam_landmark_t),           offsetof(lslam_landmark_t, m),         offsetof(lslam_landmark_t, P),
    offsetof(lslam_landmark_t, Pdep),   offsetof(lslam_landmark_t, last_seen), offsetof(lslam_landmark_t, slot),
};

static lslam_aset_t aset(lslam_filter_t *f, lslam_particle_t *pt)
{
    const lslam_aset_t s = {pt->x,       pt->P, f->dense_stride, &pt->n_active, pt->slot_lm, (unsigned char *)pt->lm,
                            &k_layout, &f->cnt.frozen, &f->cnt.reentered};
    return s;
}

/* freeze the landmark of slot u: keep its marginal, drop its cross-covariances. O(n). */
static void slot_freeze(lslam_filter_t *f, lslam_particle_t *pt, uint16_t u)
{
    const lslam_aset_t s = aset(f, pt);
    lslam_aset_freeze(&s, 2, u);
}

/* release the slot of landmark l (deletion of a tentative landmark: marginalise it out) */
static void dense_release(lslam_filter_t *f, lslam_particle_t *pt, uint16_t l)
{
    const lslam_aset_t s = aset(f, pt);
    lslam_aset_release(&s, 2, l);
}

/* a free slot, evicting the least recently seen landmark not seen in this scan if needed
 * (counted in dense_full); LSLAM_NONE when every active landmark was seen in this scan */
static uint16_t slot_get(lslam_filter_t *f, lslam_particle_t *pt)
{
    const lslam_aset_t s = aset(f, pt);
    return lslam_aset_get(&s, 2, slot_capacity(f), f->scan, 1, &f->cnt.dense_full);
}

/* a new landmark theta = p + z into slot n_active, correlated with the robot */
static void slot_append(lslam_filter_t *f, lslam_particle_t *pt, uint16_t l, float m0, float m1, const float C[3])
{
    const lslam_aset_t s = aset(f, pt);
    const float m[2] = {m0, m1};
    lslam_aset_append(&s, 2, l, m, C, 1);
}

/* re-enter frozen landmark l, observed by k, into the dense filter by covariance intersection
 * (active.h; the split or the plain form by ci_split): the proposal's heading deviation is on the
 * active side and is scaled with it. O(n^2). */
static int dense_reenter(lslam_filter_t *f, lslam_particle_t *pt, uint16_t k, uint16_t l)
{
    const lslam_aset_t s = aset(f, pt);
    float w = 1.0f;
    const int r = lslam_aset_reenter(&s, 2, l, f->scratch.Q[k], slot_capacity(f), f->scan, 1, &f->cnt.dense_full,
                                     f->prm.ci_split != 0u, f->prm.ci_w_min, f->prm.ci_w_max, &w);
    if (r == 1) {
        const float iw = 1.0f / w;
        for (int i = 0; i < 3; i++) {
            pt->hp[i] *= iw;
        }
    }
    return r < 0 ? -1 : 0;
}

/* keep the robot's 2x2 position block a covariance (diagonal positive, |correlation| <= 1,
 * symmetric) after an update stopped half way: the estimate and a later weight reset read it */
static void dense_robot_repair(lslam_filter_t *f, lslam_particle_t *pt)
{
    const uint16_t st = f->dense_stride;
    float A[3] = {PIJ(pt, st, 0, 0), PIJ(pt, st, 0, 1), PIJ(pt, st, 1, 1)};
    if (sym2_repair(A) != 0) {
        PIJ(pt, st, 0, 0) = A[0];
        PIJ(pt, st, 0, 1) = A[1];
        PIJ(pt, st, 1, 1) = A[2];
        f->cnt.psd_repairs++;
    }
}

/* a numeric fault part way through a scan: the particle is dead until resampling, but when every
 * particle faults (a weight reset) it carries on, so its robot block is left a covariance and the
 * heading deviation's joint terms (inconsistent with a half-updated block) are dropped */
static void dense_fault(lslam_filter_t *f, lslam_particle_t *pt, float *logw)
{
    dense_robot_repair(f, pt);
    pt->hp[0] = pt->hp[1] = pt->hp[2] = 0.0f;
    lslam_particle_fault(f, logw);
}

/* keep the diagonal positive; returns 0 when the state is finite (densekf.h) */
static int dense_check(lslam_filter_t *f, lslam_particle_t *pt)
{
    return lslam_dkf_check(pt->x, pt->P, f->dense_stride, dense_dim(pt), 1e-12f, &f->cnt.psd_repairs);
}

/* heading proposal, at a scan: re-enter the matched frozen landmarks, then draw the heading
 * deviation eta of the interval from its posterior given every matched observation, condition
 * the state on it and update it (the weight is p(z | past) with eta marginalised), and recompute
 * the observations at the drawn heading for the new landmarks. Two exact orders (densekf.h,
 * docs/algorithm.md 3d), the cheaper one taken (lslam_dkf_eta_first): eta drawn first from the
 * stacked innovation of the m matches, O(m^3 + m n^2), or the state augmented with eta, updated
 * and conditioned on the draw, O(m n^2 + n^2). */
static int proposal_update(lslam_filter_t *f, lslam_particle_t *pt, float *logw, uint16_t n_obs, uint16_t nm)
{
    lslam_scratch_t *sc = &f->scratch;
    const uint16_t st = f->dense_stride;
    if (n_obs == 0u) {
        return 0; /* nothing observed: the heading stays a Gaussian */
    }
    uint16_t used = 0;
    for (uint16_t i = 0; i < nm; i++) {
        const uint16_t k = sc->as.mlist[i];
        const uint16_t l = sc->as.match[k];
        if (pt->lm[l].slot == LSLAM_NONE && dense_reenter(f, pt, k, l) != 0) {
            f->cnt.dense_full++;
            sc->as.decision[k] = DEC_IGNORE;
            continue;
        }
        sc->as.mlist[used++] = k;
    }
    for (uint16_t i = 0; i < used; i++) {
        const uint16_t k = sc->as.mlist[i];
        dense_stage(sc, i, k, pt->lm[sc->as.match[k]].slot);
    }
    const float Cpe[2] = {pt->hp[1], pt->hp[2]};
    float eta = 0.0f;
    if (lslam_dkf_eta_first(2, 1, used, dense_dim(pt))) {
        f->cnt.eta_first++;
        float mu;
        float Sig;
        const float ll = lslam_dkf_eta_posterior(pt->x, pt->P, st, 2, 1, &pt->hp[0], Cpe, used, sc->ua, sc->uz, sc->uQ,
                                                 sc->uJ, sc->W, &mu, &Sig);
        if (isnan(ll)) {
            return -1;
        }
        *logw += ll;
        lslam_dkf_eta_draw(1, &mu, &Sig, &f->rng, &eta);
        lslam_dkf_eta_condition_prior(pt->x, pt->P, st, 2, 1, &pt->hp[0], Cpe, &eta);
        for (size_t i = 0; i < 2u * (size_t)used; i++) {
            sc->uz[i] += sc->uJ[i] * eta; /* the observations given the drawn deviation */
        }
        if (isnan(lslam_dkf_update_all(pt->x, pt->P, st, dense_dim(pt), 2, used, sc->ua, sc->uz, sc->uQ, NULL, 0, 0,
                                       sc->M, sc->G, LSLAM_DENSE_DIM, NULL, NULL))) {
            return -1;
        }
    } else {
        /* eta appended at index e = n */
        const uint16_t e = dense_dim(pt);
        const uint16_t n = (uint16_t)(e + 1u);
        lslam_dkf_eta_append(pt->x, pt->P, st, e, 2, 1, &pt->hp[0], Cpe);
        const float ll = lslam_dkf_update_all(pt->x, pt->P, st, n, 2, used, sc->ua, sc->uz, sc->uQ, sc->uJ, 1, 1, sc->M,
                                              sc->G, LSLAM_DENSE_DIM, &f->rng, &eta);
        if (isnan(ll)) {
            return -1;
        }
        *logw += ll;
    }
    pt->pose[2] = wrap_pi(pt->pose[2] + eta);
    pt->hp[0] = pt->hp[1] = pt->hp[2] = 0.0f;
    /* observations at the drawn heading, for the new landmarks (and the ignored ones' p0): only
     * when the scan has some */
    int unexplained = 0;
    for (uint16_t k = 0; k < n_obs; k++) {
        const uint8_t d = sc->as.decision[k];
        unexplained |= d == DEC_NEW || (d == DEC_IGNORE && f->prm.weigh_ignored != 0u);
    }
    if (unexplained) {
        lslam_obs_place(f, pt->pose[2], pt->x[0], pt->x[1], n_obs);
    }
    return 0;
}

/* p0 in the variant's measurement space: the world-frame relative position */
static float dense_p0(const lslam_filter_t *f, uint16_t k)
{
    return lslam_log_p0(f, sym2_det(f->scratch.Q[k]));
}

/* a new landmark theta = p + z: into a free slot, correlated with the robot, or (no slot left)
 * frozen with its marginal */
static void dense_start(lslam_filter_t *f, lslam_particle_t *pt, uint16_t k, uint16_t l)
{
    lslam_scratch_t *sc = &f->scratch;
    if (slot_get(f, pt) != LSLAM_NONE) {
        slot_append(f, pt, l, sc->wpt[k][0], sc->wpt[k][1], sc->Q[k]);
    } else {
        const uint16_t st = f->dense_stride;
        pt->lm[l].P[0] = PIJ(pt, st, 0, 0) + sc->Q[k][0];
        pt->lm[l].P[1] = PIJ(pt, st, 0, 1) + sc->Q[k][1];
        pt->lm[l].P[2] = PIJ(pt, st, 1, 1) + sc->Q[k][2];
        pt->lm[l].Pdep[0] = PIJ(pt, st, 0, 0);
        pt->lm[l].Pdep[1] = PIJ(pt, st, 0, 1);
        pt->lm[l].Pdep[2] = PIJ(pt, st, 1, 1);
    }
}

/* bounded: landmarks unseen for the active window are frozen (lslam); else every landmark
 * keeps its slot (lslam-exact) */
static void dense_observe(lslam_filter_t *f, lslam_particle_t *pt, float *logw, const lslam_obs_t *obs, uint16_t n,
                          int bounded)
{
    lslam_scratch_t *sc = &f->scratch;
    const lslam_params_t *prm = &f->prm;
    lslam_obs_place(f, pt->pose[2], pt->x[0], pt->x[1], n);
    /* unknown association: the candidates ranked at a position drawn from the particle's filter */
    sc->adraw.on = (uint8_t)(prm->sampled_association != 0u && prm->known_association == 0u &&
                             lslam_dkf_draw_robot(pt->P, f->dense_stride, 2, &f->rng, sc->adraw.dp, sc->adraw.w,
                                                  sc->adraw.Pi) == 0);
    const int joint = prm->joint_compat != 0u && prm->known_association == 0u;
    jc_ctx_t jcc = {f, pt};
    const lslam_joint_t jc = {jc_innov,         jc_cov,
                              &jcc,             2u,
                              prm->joint_compat, LSLAM_JOINT_BUDGET,
                              joint ? lslam_joint_z(prm->gate_chi2, 2u) : 0.0f,
                              &f->cnt.joint_runs, &f->cnt.joint_unpaired, &f->cnt.joint_cut};
    const uint16_t nm = lslam_associate(f, pt, obs, n, (const float (*)[2])sc->wpt, dense_eval, joint ? &jc : NULL);
    sc->adraw.on = 0u;
    if (prm->heading_proposal != 0u) {
        if (proposal_update(f, pt, logw, n, nm) != 0) {
            dense_fault(f, pt, logw);
            return;
        }
    } else {
        /* in the scan's order; the staged updates applied before a re-entry changes the state */
        uint16_t pending = 0;
        for (uint16_t i = 0; i < nm; i++) {
            const uint16_t k = sc->as.mlist[i];
            const uint16_t l = sc->as.match[k];
            if (pt->lm[l].slot == LSLAM_NONE) {
                if (dense_flush(f, pt, &pending, logw) != 0) {
                    dense_fault(f, pt, logw);
                    return;
                }
                if (dense_reenter(f, pt, k, l) != 0) {
                    f->cnt.dense_full++; /* every slot holds a landmark seen in this scan */
                    sc->as.lmid[k] = LSLAM_ID_UNKNOWN;
                    continue;
                }
            }
            dense_stage(sc, pending++, k, pt->lm[l].slot);
        }
        if (dense_flush(f, pt, &pending, logw) != 0) {
            dense_fault(f, pt, logw);
            return;
        }
        lslam_obs_world(f, pt->x[0], pt->x[1], n);
    }
    pt->pose[0] = pt->x[0]; /* the position updated: the misses and the evidence judged from it */
    pt->pose[1] = pt->x[1];
    lslam_unexplained(f, pt, logw, obs, n, dense_p0, dense_start);
    lslam_lm_evidence(f, pt, dense_release);
    if (bounded) {
        for (uint16_t u = pt->n_active; u-- > 0u;) {
            if (f->scan - pt->lm[pt->slot_lm[u]].last_seen >= prm->active_window) {
                slot_freeze(f, pt, u);
            }
        }
    }
    if (dense_check(f, pt) != 0) {
        dense_fault(f, pt, logw);
        return;
    }
    for (uint16_t u = 0; u < pt->n_active; u++) {
        const uint16_t a = (uint16_t)(2u + 2u * u);
        lslam_grid_move(f, pt, pt->slot_lm[u], pt->x[a], pt->x[a + 1u]);
    }
    pt->pose[0] = pt->x[0];
    pt->pose[1] = pt->x[1];
}

static void observe_bounded(lslam_filter_t *f, lslam_particle_t *pt, float *logw, const lslam_obs_t *obs, uint16_t n)
{
    dense_observe(f, pt, logw, obs, n, 1);
}

static void observe_exact(lslam_filter_t *f, lslam_particle_t *pt, float *logw, const lslam_obs_t *obs, uint16_t n)
{
    dense_observe(f, pt, logw, obs, n, 0);
}

static void dense_pos_cov(const lslam_filter_t *f, const lslam_particle_t *pt, float cov[3])
{
    const uint16_t st = f->dense_stride;
    cov[0] = PIJ(pt, st, 0, 0);
    cov[1] = PIJ(pt, st, 0, 1);
    cov[2] = PIJ(pt, st, 1, 1);
}

static uint16_t slots_bounded(const lslam_params_t *prm)
{
    return prm->active_slots;
}

static uint16_t slots_exact(const lslam_params_t *prm)
{
    (void)prm;
    return LSLAM_MAX_ACTIVE;
}

const lslam_variant_t lslam_variant_lslam = {
    .name = "lslam",
    .motion = dense_motion,
    .observe = observe_bounded,
    .pre_integrates = dense_pre_integrates,
    .gauss_get = dense_gauss_get,
    .gauss_set = dense_gauss_set,
    .pos_cov = dense_pos_cov,
    .slots = slots_bounded,
};
const lslam_variant_t lslam_variant_lslam_exact = {
    .name = "lslam-exact",
    .motion = dense_motion,
    .observe = observe_exact,
    .pre_integrates = dense_pre_integrates,
    .gauss_get = dense_gauss_get,
    .gauss_set = dense_gauss_set,
    .pos_cov = dense_pos_cov,
    .slots = slots_exact,
};
