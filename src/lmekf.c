/* The FastSLAM landmark filter: per landmark a 2x2 EKF with the range-bearing Jacobians
 * (Montemerlo et al.), shared by FastSLAM 1.0 and 2.0. See lmekf.h; O(1) per call. */
#include "lmekf.h"

#include "ekf.h"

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
    float H[4];
    float S[3];
    if (lslam_lmekf_innov(f, pt, k, l, y, H, NULL, S) != 0) {
        return NAN;
    }
    /* the landmark EKF the 6-DoF FastSLAMs use too (ekf.h: Joseph form), R = diag(range, bearing) */
    const float Rn[3] = {f->prm.sigma_range_m * f->prm.sigma_range_m, 0.0f,
                         f->prm.sigma_bearing_rad * f->prm.sigma_bearing_rad};
    lslam_landmark_t *lm = &pt->lm[l];
    const float ll = lslam_ekf_update(2, lm->m, lm->P, y, H, Rn, S);
    if (!isnan(ll)) {
        lslam_grid_move(f, pt, l, lm->m[0], lm->m[1]);
    }
    return ll;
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
