/* The FastSLAM landmark filter: per landmark a 2x2 EKF with the range-bearing Jacobians
 * (Montemerlo et al.), shared by FastSLAM 1.0 and 2.0. See lmekf.h; O(1) per call. */
#include "lmekf.h"

static int lmekf_eval(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k, uint16_t l, int with_pose,
                      float *d2, float *ll)
{
    float y[2];
    float Ht[4];
    float Hx[6] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    float S[3];
    if (lslam_lmekf_innov(f, pt, k, l, y, Ht, with_pose ? Hx : NULL, S) != 0) {
        return -1;
    }
    if (with_pose) {
        sym3_sandwich23_add(Hx, pt->Ppose, S);
    }
    return gauss2_eval(S, y[0], y[1], d2, ll);
}

int lslam_lmekf_eval1(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k, uint16_t l, float *d2,
                       float *ll)
{
    return lmekf_eval(f, pt, k, l, 0, d2, ll);
}

int lslam_lmekf_eval2(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k, uint16_t l, float *d2,
                       float *ll)
{
    return lmekf_eval(f, pt, k, l, 1, d2, ll);
}

float lslam_lmekf_update(lslam_filter_t *f, lslam_particle_t *pt, uint16_t k, uint16_t l)
{
    float y[2];
    float Ht[4];
    float S[3];
    float Si[3];
    if (lslam_lmekf_innov(f, pt, k, l, y, Ht, NULL, S) != 0) {
        return NAN;
    }
    const float det = sym2_inv(S, Si);
    if (!(det > 0.0f)) {
        return NAN;
    }
    lslam_landmark_t *lm = &pt->lm[l];
    float *P = lm->P;
    /* PHt = P Ht^T (2x2), K = PHt Si */
    const float PHt[4] = {P[0] * Ht[0] + P[1] * Ht[1], P[0] * Ht[2] + P[1] * Ht[3], P[1] * Ht[0] + P[2] * Ht[1],
                          P[1] * Ht[2] + P[2] * Ht[3]};
    float K[4];
    mat2_mul_sym2(PHt, Si, K);
    lm->m[0] += K[0] * y[0] + K[1] * y[1];
    lm->m[1] += K[2] * y[0] + K[3] * y[1];
    /* Joseph: (I - K H) P (I - K H)^T + K R K^T */
    const float A[4] = {1.0f - (K[0] * Ht[0] + K[1] * Ht[2]), -(K[0] * Ht[1] + K[1] * Ht[3]),
                        -(K[2] * Ht[0] + K[3] * Ht[2]), 1.0f - (K[2] * Ht[1] + K[3] * Ht[3])};
    float AP[3];
    sym2_sandwich(A, P, AP);
    const float rr = f->prm.sigma_range_m * f->prm.sigma_range_m;
    const float bb = f->prm.sigma_bearing_rad * f->prm.sigma_bearing_rad;
    P[0] = AP[0] + K[0] * K[0] * rr + K[1] * K[1] * bb;
    P[1] = AP[1] + K[0] * K[2] * rr + K[1] * K[3] * bb;
    P[2] = AP[2] + K[2] * K[2] * rr + K[3] * K[3] * bb;
    lslam_grid_move(f, pt, l, lm->m[0], lm->m[1]);
    return gauss_ll(sym2_quad(Si, y[0], y[1]), det);
}

/* p0 in range-bearing space: the same for every observation */
static float lmekf_p0(const lslam_filter_t *f, uint16_t k)
{
    (void)k;
    const float det_meas = f->prm.sigma_range_m * f->prm.sigma_range_m * f->prm.sigma_bearing_rad *
                           f->prm.sigma_bearing_rad;
    return lslam_log_p0(f, det_meas);
}

/* a new landmark at the observation's world point with its covariance */
static void lmekf_start(lslam_filter_t *f, lslam_particle_t *pt, uint16_t k, uint16_t l)
{
    const lslam_scratch_t *sc = &f->scratch;
    pt->lm[l].P[0] = sc->Q[k][0];
    pt->lm[l].P[1] = sc->Q[k][1];
    pt->lm[l].P[2] = sc->Q[k][2];
}

void lslam_lmekf_unexplained(lslam_filter_t *f, lslam_particle_t *pt, float *logw, const lslam_obs_t *obs,
                             uint16_t n)
{
    lslam_unexplained(f, pt, logw, obs, n, lmekf_p0, lmekf_start);
}

void lslam_lmekf_pose_cov(const lslam_filter_t *f, const lslam_particle_t *pt, float cov[3])
{
    (void)f;
    cov[0] = pt->Ppose[0];
    cov[1] = pt->Ppose[1];
    cov[2] = pt->Ppose[3];
}
