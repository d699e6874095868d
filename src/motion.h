/* Internal interface of the car's noise models (src/car.c) for the filter variants. */
#ifndef LSLAM_MOTION_H
#define LSLAM_MOTION_H

#include "lslam/filter.h"

/* the std of the second control: the steering's for a car, the yaw rate's for the rate model */
static inline float lslam_sigma_u1(const lslam_params_t *prm)
{
    return prm->vehicle.motion == LSLAM_MOTION_RATE ? prm->sigma_omega_rps : prm->sigma_steer_rad;
}

/* one control hypothesis: (v, u1) plus white noise of the parameters' std, a car's steering
 * clamped to its model's range. Two normal draws. */
static inline void lslam_sample_control(const lslam_params_t *prm, lslam_rng_t *rng, float v, float s, float *vo, float *so)
{
    const float nv = lslam_rng_normal(rng);
    const float ns = lslam_rng_normal(rng);
    *vo = v + prm->sigma_v_mps * nv;
    float st = s + lslam_sigma_u1(prm) * ns;
    if (prm->vehicle.motion == LSLAM_MOTION_RATE) {
        *so = st;
        return;
    }
    if (st > LSLAM_MAX_STEER_RAD) {
        st = LSLAM_MAX_STEER_RAD;
    } else if (st < -LSLAM_MAX_STEER_RAD) {
        st = -LSLAM_MAX_STEER_RAD;
    }
    *so = st;
}

/* L-SLAM motion of one particle over dt at heading phi with the measured controls (v, u1): draws
 * the particle's control hypothesis (or takes the increment to the heading phi_given), returns
 * its heading increment, and gives the translation increment u and its noise Q conditioned on
 * that increment (lslam_translation_given). */
float lslam_heading_motion(const lslam_params_t *prm, lslam_rng_t *rng, float phi, float dt, float v, float s,
                           const float *phi_given, float u[2], float Q[3]);

/* a translation increment u with noise Q {xx, xy, yy} added to a position p and its covariance
 * entries */
static inline void lslam_motion_add(float p[2], float *pxx, float *pxy, float *pyy, const float u[2], const float Q[3])
{
    p[0] += u[0];
    p[1] += u[1];
    *pxx += Q[0];
    *pxy += Q[1];
    *pyy += Q[2];
}

#endif /* LSLAM_MOTION_H */
