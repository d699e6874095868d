/**
 * @file model3.h
 * @brief 6-DoF models (paper section 2.2): the airplane-like kinematics of eq. 3, a general
 * rigid body driven by body-frame velocity and angular rates, and the spherical range sensor of
 * eqs. 5-8.
 *
 * Orientation is a rotation matrix R (row-major float[9], body to world: a body vector b is R b
 * in the world), kept orthonormal by re-orthonormalisation after every step; no Euler angle is
 * used in any step (eq. 4's angles are an output only, lslam_r3_euler). Body axes: X ahead
 * (the vehicle's heading direction), Y left, Z up. All functions are O(1), pure, float.
 */
#ifndef LSLAM_MODEL3_H
#define LSLAM_MODEL3_H

#include "lslam/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** R <- R exp([w]x): the body-frame rotation by the rotation vector w (rad), Rodrigues' formula
 *  with its series near zero, then re-orthonormalised. */
void lslam_r3_rotate_body(float R[9], const float w[3]);

/** Re-orthonormalise R (columns by Gram-Schmidt from the first: X, then Y, Z = X x Y). */
void lslam_r3_orthonormalise(float R[9]);

/** The XYZ Euler angles of eq. 4 (roll a about X, pitch b about Y, yaw c about Z), for output:
 *  c = atan2(R21, R11), b = atan2(-R31, cos c R11 + sin c R21), a = atan2(R32, R33). */
void lslam_r3_euler(const float R[9], float *roll, float *pitch, float *yaw);

/** Eq. 3, the airplane-like vehicle: speed v along body X, roll rate wx and pitch rate wy, over
 *  dt: p += v dt (R e_x) (eq. 3's cos b cos c, cos b sin c, -sin b is R's first column, written
 *  without the angles), R <- R RotY(wy dt) RotX(wx dt).
 *  @return LSLAM_ERR_NUMERIC for a non-finite input (p and R untouched). */
lslam_status_t lslam_airplane_step(float p[3], float R[9], float v, float wx, float wy, float dt);

/** A rigid body with body-frame velocity vb and angular rates wb (an IMU, wheel or visual
 *  odometry): p += dt R vb, R <- R exp([wb dt]x). @return LSLAM_ERR_NUMERIC for a non-finite
 *  input (p and R untouched). */
lslam_status_t lslam_rigid_step(float p[3], float R[9], const float vb[3], const float wb[3], float dt);

/** Eq. 5: range d, azimuth s1 (from body X towards Y) and elevation s2 (from the X-Y plane towards
 *  Z) to the body-frame point z, with the first-order covariance Q = J diag(sd^2, s1^2, s2^2) J^T
 *  packed {xx, xy, xz, yy, yz, zz}. */
void lslam_sph_to_body(float d, float az, float el, float sd, float saz, float sel, float z[3], float Q[6]);

/** Eqs. 7-8: range, azimuth and elevation of the world point t seen from (p, R), and the Jacobian
 *  with respect to t (row-major 3x3; that with respect to p is its negative), may be NULL.
 *  @return LSLAM_ERR_SINGULAR when t is within 1e-3 m of p or straight above or below it. */
lslam_status_t lslam_sph_predict(const float p[3], const float R[9], const float t[3], float out[3], float Ht[9]);

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_MODEL3_H */
