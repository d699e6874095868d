/**
 * @file model.h
 * @brief Planar vehicle kinematics - the car of paper eq. 1 and the rate model (v, omega) - and
 * the range-bearing sensor (paper eq. 2).
 *
 * Car (LSLAM_MOTION_CAR). The tracked point is the laser, a_m ahead of the rear axle and b_m left
 * of the axis. The
 * control is the measured wheel speed v (of the encoder wheel, H_m off the rear-axle centre) and
 * the steering angle s. With the wheel-speed-to-centre correction vc = v / (1 - tan(s) H / L):
 *   p_x += dt vc (cos phi - tan(s)/L (a sin phi + b cos phi))
 *   p_y += dt vc (sin phi + tan(s)/L (a cos phi - b sin phi))
 *   phi += dt vc tan(s) / L
 * a = b = H = 0 gives the bicycle model used by the simulators.
 *
 * Rate model (LSLAM_MOTION_RATE), for robots that report their speed v along the body axis and
 * their yaw rate omega (differential drive, skid steer, tracked vehicles, visual or inertial
 * odometry). The tracked point is the sensor, a_m ahead of the centre of rotation and b_m left:
 *   p_x += dt (v cos phi - omega (a sin phi + b cos phi))
 *   p_y += dt (v sin phi + omega (a cos phi - b sin phi))
 *   phi += dt omega
 * It turns on the spot (v = 0) and reverses; L_m and H_m are unused.
 *
 * Both are one form, the pose rate affine in the speed:
 *   position rate = v g(phi, u1) + u1 k(phi),  heading rate = v w(u1) + u1 kw
 * with u1 the second control (steering s, or omega): car k = 0, kw = 0; rate model g = (cos, sin),
 * w = 0, k = the sensor's lever arm, kw = 1. The filters use only this form
 * (lslam_motion_rates). All functions are O(1), pure.
 */
#ifndef LSLAM_MODEL_H
#define LSLAM_MODEL_H

#include "lslam/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The vehicle's motion model (lslam_vehicle_t.motion). */
typedef enum {
    LSLAM_MOTION_CAR = 0, /**< controls: wheel speed v [m/s], steering angle s [rad] (eq. 1) */
    LSLAM_MOTION_RATE = 1 /**< controls: speed v [m/s], yaw rate omega [rad/s] */
} lslam_motion_t;

/** The vehicle: its motion model and geometry. A zero `motion` is the car. */
typedef struct {
    float L_m;       /**< car: distance between the axles, > 0 */
    float H_m;       /**< car: encoder wheel offset from the rear-axle centre */
    float a_m;       /**< laser ahead of the rear axle (rate model: of the centre of rotation) */
    float b_m;       /**< laser left of the longitudinal axis */
    uint32_t motion; /**< lslam_motion_t */
} lslam_vehicle_t;

/** A robot reporting (v, omega) with its sensor a_m ahead of and b_m left of the centre of
 *  rotation (LSLAM_MOTION_RATE). */
lslam_vehicle_t lslam_vehicle_rate(float a_m, float b_m);

/** The pose rates of either motion model in the common form above, at heading phi and second
 *  control u1, with their derivatives. */
typedef struct {
    float g[2];  /**< position rate per unit of speed */
    float w;     /**< heading rate per unit of speed */
    float dg[5]; /**< dgx/dphi, dgy/dphi, dgx/du1, dgy/du1, dw/du1 */
    float k[2];  /**< position rate per unit of u1 */
    float kw;    /**< heading rate per unit of u1 */
    float dk[2]; /**< dkx/dphi, dky/dphi */
} lslam_motion_rates_t;

/** Rates of vehicle `veh` at heading phi and second control u1 (steering or yaw rate).
 *  @return LSLAM_OK; LSLAM_ERR_NUMERIC outside the model's domain (the car's, see
 *  lslam_car_rates; a non-finite input; an unknown motion): every output is then 0. */
lslam_status_t lslam_motion_rates(const lslam_vehicle_t *veh, float phi, float u1, lslam_motion_rates_t *o);

/** The ACFR "Ute" of the Car Park and Victoria Park datasets: L 2.83, H 0.76, a 3.78, b 0.50
 *  (a car). */
lslam_vehicle_t lslam_car_acfr(void);

/** A bicycle with wheelbase L_m (a = b = H = 0; a car). */
lslam_vehicle_t lslam_car_bicycle(float L_m);

/** Steering magnitude beyond which the model is rejected (tan grows without bound). */
#define LSLAM_MAX_STEER_RAD 1.2f

/**
 * Rates of the car per unit of measured wheel speed at heading phi and steering s:
 * position rate (g[0], g[1]) and heading rate *w, so that over dt at speed v the pose moves by
 * dt v (g[0], g[1], w). Also the derivatives with respect to phi and s when dg is not NULL:
 * dg = {dgx/dphi, dgy/dphi, dgx/ds, dgy/ds, dw/ds}.
 * @return LSLAM_ERR_NUMERIC when |s| > LSLAM_MAX_STEER_RAD or 1 - tan(s) H/L <= 0.05; every output is
 * then 0 (no motion).
 */
lslam_status_t lslam_car_rates(const lslam_vehicle_t *car, float phi, float steer, float g[2], float *w,
                               float dg[5]);

/** Sensor frame to world: relative position of the landmark (z = theta - p) for range d and bearing
 *  b at heading phi, and the first-order covariance Q = J diag(sd^2, sb^2) J^T (paper eq. 18) as
 *  {xx, xy, yy}. O(1). */
void lslam_rb_to_rel(float d, float b, float phi, float sd, float sb, float z[2], float Q[3]);

/** Predicted range and bearing of landmark (tx, ty) from pose, with the Jacobians with respect to
 *  the landmark (Ht, row-major 2x2) and to the pose (Hx, row-major 2x3), either may be NULL.
 *  @return LSLAM_ERR_SINGULAR when the landmark is closer than 1e-3 m to the pose. */
lslam_status_t lslam_rb_predict(const float pose[3], float tx, float ty, float *d, float *b,
                                float Ht[4], float Hx[6]);

/** Wrap an angle to (-pi, pi]. */
float lslam_wrap(float a);

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_MODEL_H */
