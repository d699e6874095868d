/* lslam-paper: the paper's per-landmark [p; theta_j] linear Kalman filters (eqs. 13-23) with its
 * Kalman smoothing pass (eqs. 25-30, written in the standard Rauch-Tung-Striebel form), kept as a
 * documented comparison. docs/algorithm.md section 5 gives the reading of the text used here and
 * why it is not sound (stale cross-covariances count robot information twice). Not the default.
 *
 * Per particle: the sampled heading, a robot track (mean, covariance) predicted by B u and Q,
 * a ring buffer of the last W scans of that track, and per landmark a 4-state filter whose robot
 * part is predicted lazily (offset form: p_j(now) = stored + sum of B u; P_pp likewise with Q).
 * Cost per scan: O(m (c + W)). */
#include <string.h>

#include "internal.h"

#if LSLAM_WITH_PAPER

static void paper_motion(lslam_filter_t *f, lslam_particle_t *pt, float dt, const float *phi_given)
{
    float u[2];
    float Q[3];
    const float dphi = lslam_heading_motion(&f->prm, &f->rng, pt->pose[2], dt, f->v_mps, f->u1, phi_given,
                                            u, Q);
    lslam_motion_add(pt->pose, &pt->Ppose[0], &pt->Ppose[1], &pt->Ppose[3], u, Q);
    lslam_motion_add(pt->cum_u, &pt->cum_q[0], &pt->cum_q[1], &pt->cum_q[2], u, Q); /* the running sums */
    pt->pose[2] = wrap_pi(pt->pose[2] + dphi);
}

/* landmark l's filter brought to now: robot part p, Ppp */
static void robot_copy(const lslam_particle_t *pt, uint16_t l, float p[2], float Ppp[3])
{
    const lslam_paper_lm_t *e = &pt->plm[l];
    p[0] = e->p[0] + pt->cum_u[0];
    p[1] = e->p[1] + pt->cum_u[1];
    Ppp[0] = e->Ppp[0] + pt->cum_q[0];
    Ppp[1] = e->Ppp[1] + pt->cum_q[1];
    Ppp[2] = e->Ppp[2] + pt->cum_q[2];
}

/* innovation and S = H Sigma H^T + Q of observation k against landmark l's 4-state filter */
static void paper_innov(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k, uint16_t l,
                        float y[2], float S[3])
{
    const lslam_scratch_t *sc = &f->scratch;
    const lslam_landmark_t *lm = &pt->lm[l];
    const float *C = pt->plm[l].Ppt;
    float p[2];
    float Ppp[3];
    robot_copy(pt, l, p, Ppp);
    y[0] = sc->z[k][0] - (lm->m[0] - p[0]);
    y[1] = sc->z[k][1] - (lm->m[1] - p[1]);
    S[0] = Ppp[0] + lm->P[0] - 2.0f * C[0] + sc->Q[k][0];
    S[1] = Ppp[1] + lm->P[1] - C[1] - C[2] + sc->Q[k][1];
    S[2] = Ppp[2] + lm->P[2] - 2.0f * C[3] + sc->Q[k][2];
}

static int paper_eval(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k, uint16_t l,
                      float *d2, float *ll)
{
    float y[2];
    float S[3];
    paper_innov(f, pt, k, l, y, S);
    return gauss2_eval(S, y[0], y[1], d2, ll);
}

/* eq. 23 on the 4-state filter of landmark l; returns the log-likelihood or NAN */
static float paper_update(lslam_filter_t *f, lslam_particle_t *pt, uint16_t k, uint16_t l)
{
    float y[2];
    float S[3];
    float Si[3];
    paper_innov(f, pt, k, l, y, S);
    const float det = sym2_inv(S, Si);
    if (!(det > 0.0f)) {
        return NAN;
    }
    lslam_landmark_t *lm = &pt->lm[l];
    lslam_paper_lm_t *e = &pt->plm[l];
    float p[2];
    float Ppp[3];
    robot_copy(pt, l, p, Ppp);
    const float *C = e->Ppt; /* [p][theta] */
    /* M = Sigma H^T: robot rows Mp = Ppt - Ppp, landmark rows Mt = Ptt - Ptp */
    const float Mp[2][2] = {{C[0] - Ppp[0], C[1] - Ppp[1]}, {C[2] - Ppp[1], C[3] - Ppp[2]}};
    const float Mt[2][2] = {{lm->P[0] - C[0], lm->P[1] - C[2]}, {lm->P[1] - C[1], lm->P[2] - C[3]}};
    float Kp[2][2];
    float Kt[2][2];
    for (int r = 0; r < 2; r++) {
        Kp[r][0] = Mp[r][0] * Si[0] + Mp[r][1] * Si[1];
        Kp[r][1] = Mp[r][0] * Si[1] + Mp[r][1] * Si[2];
        Kt[r][0] = Mt[r][0] * Si[0] + Mt[r][1] * Si[1];
        Kt[r][1] = Mt[r][0] * Si[1] + Mt[r][1] * Si[2];
    }
    p[0] += Kp[0][0] * y[0] + Kp[0][1] * y[1];
    p[1] += Kp[1][0] * y[0] + Kp[1][1] * y[1];
    lm->m[0] += Kt[0][0] * y[0] + Kt[0][1] * y[1];
    lm->m[1] += Kt[1][0] * y[0] + Kt[1][1] * y[1];
    /* Sigma -= K M^T, block by block */
    Ppp[0] -= Kp[0][0] * Mp[0][0] + Kp[0][1] * Mp[0][1];
    Ppp[1] -= Kp[0][0] * Mp[1][0] + Kp[0][1] * Mp[1][1];
    Ppp[2] -= Kp[1][0] * Mp[1][0] + Kp[1][1] * Mp[1][1];
    float Cn[4];
    Cn[0] = C[0] - (Kp[0][0] * Mt[0][0] + Kp[0][1] * Mt[0][1]);
    Cn[1] = C[1] - (Kp[0][0] * Mt[1][0] + Kp[0][1] * Mt[1][1]);
    Cn[2] = C[2] - (Kp[1][0] * Mt[0][0] + Kp[1][1] * Mt[0][1]);
    Cn[3] = C[3] - (Kp[1][0] * Mt[1][0] + Kp[1][1] * Mt[1][1]);
    lm->P[0] -= Kt[0][0] * Mt[0][0] + Kt[0][1] * Mt[0][1];
    lm->P[1] -= Kt[0][0] * Mt[1][0] + Kt[0][1] * Mt[1][1];
    lm->P[2] -= Kt[1][0] * Mt[1][0] + Kt[1][1] * Mt[1][1];
    for (int i = 0; i < 4; i++) {
        e->Ppt[i] = Cn[i];
    }
    e->p[0] = p[0] - pt->cum_u[0];
    e->p[1] = p[1] - pt->cum_u[1];
    for (int i = 0; i < 3; i++) {
        e->Ppp[i] = Ppp[i] - pt->cum_q[i];
    }
    e->stamp = f->scan;
    lslam_grid_move(f, pt, l, lm->m[0], lm->m[1]);
    return gauss_ll(sym2_quad(Si, y[0], y[1]), det);
}

/* backward pass: the track correction (dp, dP) at the newest step goes back through the ring
 * buffer with gains C_k = P_k|k (P_k|k + Q_k)^-1; a landmark last updated at step k takes
 * dtheta = P_theta,p P_pp^-1 dp_k (eq. 28, lower row) and the matching covariance change */
static void paper_smooth(lslam_filter_t *f, lslam_particle_t *pt, const float dp_t[2], const float dP_t[3])
{
    float dp[2] = {dp_t[0], dp_t[1]};
    float dP[3] = {dP_t[0], dP_t[1], dP_t[2]};
    uint16_t idx = pt->track_head;
    for (uint16_t step = 0; step < pt->track_len; step++) {
        lslam_track_entry_t *e = &pt->track[idx];
        const uint32_t k_scan = f->scan - 1u - step;
        /* C = P (P + Q)^-1 */
        const float T[3] = {e->P[0] + e->Q[0], e->P[1] + e->Q[1], e->P[2] + e->Q[2]};
        float Ti[3];
        if (!(sym2_inv(T, Ti) > 0.0f)) {
            break;
        }
        const float Pm[4] = {e->P[0], e->P[1], e->P[1], e->P[2]};
        float C[4];
        mat2_mul_sym2(Pm, Ti, C);
        if (sqrtf(fabsf(C[0] * C[3] - C[1] * C[2])) < f->prm.smooth_gain_min) {
            break;
        }
        const float n0 = C[0] * dp[0] + C[1] * dp[1];
        const float n1 = C[2] * dp[0] + C[3] * dp[1];
        dp[0] = n0;
        dp[1] = n1;
        /* dP <- C dP C^T */
        float dPn[3];
        sym2_sandwich(C, dP, dPn);
        dP[0] = dPn[0];
        dP[1] = dPn[1];
        dP[2] = dPn[2];
        e->p[0] += dp[0];
        e->p[1] += dp[1];
        for (uint16_t j = 0; j < e->n_obs; j++) {
            const uint16_t l = e->lm[j];
            if (l == LSLAM_NONE || pt->plm[l].stamp != k_scan) {
                continue; /* updated again since: its cross-covariance is no longer with p_k */
            }
            lslam_landmark_t *lm = &pt->lm[l];
            lslam_paper_lm_t *pl = &pt->plm[l];
            const float Pk[3] = {pl->Ppp[0] + e->cq[0], pl->Ppp[1] + e->cq[1], pl->Ppp[2] + e->cq[2]};
            float Pki[3];
            if (!(sym2_inv(Pk, Pki) > 0.0f)) {
                continue;
            }
            /* G = P_theta,p Pk^-1, with P_theta,p = Ppt^T */
            const float *X = pl->Ppt;
            const float G00 = X[0] * Pki[0] + X[2] * Pki[1];
            const float G01 = X[0] * Pki[1] + X[2] * Pki[2];
            const float G10 = X[1] * Pki[0] + X[3] * Pki[1];
            const float G11 = X[1] * Pki[1] + X[3] * Pki[2];
            /* covariance: Ptt += G dP G^T */
            const float B00 = G00 * dP[0] + G01 * dP[1];
            const float B01 = G00 * dP[1] + G01 * dP[2];
            const float B10 = G10 * dP[0] + G11 * dP[1];
            const float B11 = G10 * dP[1] + G11 * dP[2];
            const float Pt[3] = {lm->P[0] + B00 * G00 + B01 * G01, lm->P[1] + B00 * G10 + B01 * G11,
                                 lm->P[2] + B10 * G10 + B11 * G11};
            const float Pp[3] = {Pk[0] + dP[0], Pk[1] + dP[1], Pk[2] + dP[2]};
            if (!sym2_pd(Pt) || !sym2_pd(Pp)) {
                f->cnt.psd_repairs++; /* the smoothed covariance is not PD: keep the filtered one */
                continue;
            }
            lm->m[0] += G00 * dp[0] + G01 * dp[1];
            lm->m[1] += G10 * dp[0] + G11 * dp[1];
            lm->P[0] = Pt[0];
            lm->P[1] = Pt[1];
            lm->P[2] = Pt[2];
            pl->p[0] += dp[0];
            pl->p[1] += dp[1];
            for (int i = 0; i < 3; i++) {
                pl->Ppp[i] = Pp[i] - e->cq[i];
            }
            /* cov(p_k, theta | t) = Pp G^T */
            pl->Ppt[0] = Pp[0] * G00 + Pp[1] * G01;
            pl->Ppt[1] = Pp[0] * G10 + Pp[1] * G11;
            pl->Ppt[2] = Pp[1] * G00 + Pp[2] * G01;
            pl->Ppt[3] = Pp[1] * G10 + Pp[2] * G11;
            lslam_grid_move(f, pt, l, lm->m[0], lm->m[1]);
        }
        idx = (uint16_t)(idx == 0u ? LSLAM_SMOOTH_WINDOW - 1u : idx - 1u);
    }
}

/* p0 in the variant's measurement space: the world-frame relative position */
static float paper_p0(const lslam_filter_t *f, uint16_t k)
{
    return lslam_log_p0(f, sym2_det(f->scratch.Q[k]));
}

/* a new landmark's [p; theta] filter from the track, theta = p + z */
static void paper_start(lslam_filter_t *f, lslam_particle_t *pt, uint16_t k, uint16_t l)
{
    lslam_scratch_t *sc = &f->scratch;
    lslam_landmark_t *lm = &pt->lm[l];
    lslam_paper_lm_t *e = &pt->plm[l];
    const float Pp[3] = {pt->Ppose[0], pt->Ppose[1], pt->Ppose[3]};
    lm->P[0] = Pp[0] + sc->Q[k][0];
    lm->P[1] = Pp[1] + sc->Q[k][1];
    lm->P[2] = Pp[2] + sc->Q[k][2];
    e->Ppt[0] = Pp[0];
    e->Ppt[1] = Pp[1];
    e->Ppt[2] = Pp[1];
    e->Ppt[3] = Pp[2];
    e->p[0] = pt->pose[0] - pt->cum_u[0];
    e->p[1] = pt->pose[1] - pt->cum_u[1];
    for (int i = 0; i < 3; i++) {
        e->Ppp[i] = Pp[i] - pt->cum_q[i];
    }
    e->stamp = f->scan;
    if (sc->n_upd < LSLAM_SMOOTH_OBS) {
        sc->upd[sc->n_upd++] = l;
    }
}

static void paper_observe(lslam_filter_t *f, lslam_particle_t *pt, float *logw, const lslam_obs_t *obs, uint16_t n)
{
    lslam_scratch_t *sc = &f->scratch;
    lslam_obs_place(f, pt->pose[2], pt->pose[0], pt->pose[1], n);
    if (pt->track_len > 0u) { /* the previous entry learns the process noise since it */
        lslam_track_entry_t *prev = &pt->track[pt->track_head];
        for (int i = 0; i < 3; i++) {
            prev->Q[i] = pt->cum_q[i] - prev->cq[i];
        }
    }
    const uint16_t nm = lslam_associate(f, pt, obs, n, (const float (*)[2])sc->wpt, paper_eval, NULL);
    const float p_pred[2] = {pt->pose[0], pt->pose[1]};
    const float P_pred[3] = {pt->Ppose[0], pt->Ppose[1], pt->Ppose[3]};
    sc->n_upd = 0;
    for (uint16_t i = 0; i < nm; i++) {
        const uint16_t k = sc->as.mlist[i];
        const uint16_t l = sc->as.match[k];
        const float ll = paper_update(f, pt, k, l);
        if (isnan(ll)) {
            lslam_particle_fault(f, logw);
            return;
        }
        *logw += ll;
        if (i == 0u) { /* the track takes the robot part of the most likely filter (eq. 22) */
            float p[2];
            float Ppp[3];
            robot_copy(pt, l, p, Ppp);
            pt->pose[0] = p[0];
            pt->pose[1] = p[1];
            if (sym2_repair(Ppp) != 0) {
                f->cnt.psd_repairs++; /* cancellation against the cumulative process noise */
            }
            pt->Ppose[0] = Ppp[0];
            pt->Ppose[1] = Ppp[1];
            pt->Ppose[3] = Ppp[2];
        }
        if (sc->n_upd < LSLAM_SMOOTH_OBS) {
            sc->upd[sc->n_upd++] = l;
        }
    }
    if (nm > 0u && pt->track_len > 0u) {
        const float dp[2] = {pt->pose[0] - p_pred[0], pt->pose[1] - p_pred[1]};
        const float dP[3] = {pt->Ppose[0] - P_pred[0], pt->Ppose[1] - P_pred[1], pt->Ppose[3] - P_pred[2]};
        paper_smooth(f, pt, dp, dP);
    }
    lslam_obs_world(f, pt->pose[0], pt->pose[1], n);
    lslam_unexplained(f, pt, logw, obs, n, paper_p0, paper_start);
    /* push this scan's track entry (before negative evidence: a deletion renames landmarks by
     * swap-remove, and the renaming must reach this entry too) */
    pt->track_head = (uint16_t)((pt->track_head + 1u) % LSLAM_SMOOTH_WINDOW);
    if (pt->track_len < LSLAM_SMOOTH_WINDOW) {
        pt->track_len++;
    }
    lslam_track_entry_t *e = &pt->track[pt->track_head];
    e->p[0] = pt->pose[0];
    e->p[1] = pt->pose[1];
    e->P[0] = pt->Ppose[0];
    e->P[1] = pt->Ppose[1];
    e->P[2] = pt->Ppose[3];
    for (int i = 0; i < 3; i++) {
        e->Q[i] = 0.0f;
        e->cq[i] = pt->cum_q[i];
    }
    e->n_obs = sc->n_upd;
    for (uint16_t j = 0; j < sc->n_upd; j++) {
        e->lm[j] = sc->upd[j];
    }
    lslam_lm_evidence(f, pt, NULL);
    if (!isfinite(pt->pose[0]) || !isfinite(pt->pose[1]) || !isfinite(pt->Ppose[0])) {
        lslam_particle_fault(f, logw);
    }
}

static void paper_pos_cov(const lslam_filter_t *f, const lslam_particle_t *pt, float cov[3])
{
    (void)f;
    cov[0] = pt->Ppose[0];
    cov[1] = pt->Ppose[1];
    cov[2] = pt->Ppose[3];
}

static uint16_t paper_slots(const lslam_params_t *prm)
{
    (void)prm;
    return 0u;
}

static void paper_copy(lslam_particle_t *dst, const lslam_particle_t *src)
{
    memcpy(dst->plm, src->plm, sizeof(dst->plm[0]) * src->n_lm);
    memcpy(dst->track, src->track, sizeof(dst->track));
    dst->track_head = src->track_head;
    dst->track_len = src->track_len;
}

static void track_rename(lslam_particle_t *pt, uint16_t from, uint16_t to)
{
    /* the valid entries of the ring: head, head - 1, ... (track_len of them) */
    uint16_t e = pt->track_head;
    for (uint16_t step = 0; step < pt->track_len; step++) {
        lslam_track_entry_t *te = &pt->track[e];
        e = (uint16_t)(e == 0u ? LSLAM_SMOOTH_WINDOW - 1u : e - 1u);
        for (uint16_t j = 0; j < te->n_obs; j++) {
            if (te->lm[j] == from) {
                te->lm[j] = to;
            }
        }
    }
}

/* a landmark record removed (to == LSLAM_NONE) or moved: its filter and the track's references */
static void paper_renamed(lslam_particle_t *pt, uint16_t from, uint16_t to)
{
    if (to != LSLAM_NONE) {
        pt->plm[to] = pt->plm[from];
    }
    track_rename(pt, from, to);
}

const lslam_variant_t lslam_variant_lslam_paper = {
    .name = "lslam-paper",
    .motion = paper_motion,
    .observe = paper_observe,
    .pos_cov = paper_pos_cov,
    .slots = paper_slots,
    .copy_extra = paper_copy,
    .lm_renamed = paper_renamed,
};

#else

const lslam_variant_t lslam_variant_lslam_paper = {.name = "lslam-paper"};

#endif /* LSLAM_WITH_PAPER */
