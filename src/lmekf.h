/* The FastSLAM landmark filter (internal): one 2x2 EKF per landmark, measured in range and
 * bearing from the particle's pose, shared by FastSLAM 1.0 and 2.0 (src/lmekf.c). */
#ifndef LSLAM_LMEKF_H
#define LSLAM_LMEKF_H

#include "internal.h"

/* innovation y of observation k against landmark l from the particle's pose, the Jacobians Ht
 * (landmark, 2x2) and Hx (pose, 2x3; may be NULL) and S = Ht P Ht^T + R; -1 when the landmark
 * sits on the pose */
static inline int lslam_lmekf_innov(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k, uint16_t l,
                                    float y[2], float Ht[4], float Hx[6], float S[3])
{
    const lslam_landmark_t *lm = &pt->lm[l];
    float d;
    float b;
    if (lslam_rb_predict(pt->pose, lm->m[0], lm->m[1], &d, &b, Ht, Hx) != LSLAM_OK) {
        return -1;
    }
    y[0] = f->scratch.rb[k][0] - d;
    y[1] = wrap_pi(f->scratch.rb[k][1] - b);
    sym2_sandwich(Ht, lm->P, S);
    const float sr = f->prm.sigma_range_m;
    const float sb = f->prm.sigma_bearing_rad;
    S[0] += sr * sr;
    S[2] += sb * sb;
    return 0;
}

/* Mahalanobis^2 and log-likelihood of observation k against landmark l (lslam_eval_fn):
 * eval1 from the particle's pose (FastSLAM 1.0), eval2 with the pose covariance Ppose in S too
 * (FastSLAM 2.0). 0 = valid */
int lslam_lmekf_eval1(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k, uint16_t l, float *d2,
                       float *ll);
int lslam_lmekf_eval2(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k, uint16_t l, float *d2,
                       float *ll);

/* EKF update of landmark l with observation k (Joseph form); the innovation's log-likelihood,
 * NAN when the update is impossible */
float lslam_lmekf_update(lslam_filter_t *f, lslam_particle_t *pt, uint16_t k, uint16_t l);

/* new landmarks (and the ignore band's weights) in range-bearing space, at scratch.wpt */
void lslam_lmekf_unexplained(lslam_filter_t *f, lslam_particle_t *pt, float *logw, const lslam_obs_t *obs,
                             uint16_t n);

/* the particle's position covariance {xx, xy, yy} from Ppose (FastSLAM 2.0's proposal) */
void lslam_lmekf_pose_cov(const lslam_filter_t *f, const lslam_particle_t *pt, float cov[3]);

#endif /* LSLAM_LMEKF_H */
