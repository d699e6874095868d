/* Host-side geometry shared by the tools (C and C++): angle wrapping in double, and dead
 * reckoning with the core's motion models. */
#ifndef LSLAM_TOOLS_GEOM_H
#define LSLAM_TOOLS_GEOM_H

#include <math.h>

#include "lslam/model.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* wrap to (-pi, pi] */
static inline double geom_wrap(double a)
{
    while (a > M_PI) a -= 2.0 * M_PI;
    while (a <= -M_PI) a += 2.0 * M_PI;
    return a;
}

/* dead reckoning: pose (x, y, phi) moved by dt seconds at the measured controls (v, u1) with the
 * core's motion model (lslam_motion_rates; a car's steering clamped to its range), the
 * integration in double. Not wrapped. */
static inline void geom_dr_step(const lslam_vehicle_t *car, double pose[3], double v, double s, double dt)
{
    if (car->motion == LSLAM_MOTION_CAR) {
        if (s > LSLAM_MAX_STEER_RAD) s = LSLAM_MAX_STEER_RAD;
        if (s < -LSLAM_MAX_STEER_RAD) s = -LSLAM_MAX_STEER_RAD;
    }
    lslam_motion_rates_t r;
    if (lslam_motion_rates(car, (float)pose[2], (float)s, &r) != LSLAM_OK) {
        return; /* a vehicle the filter refuses too */
    }
    pose[0] += dt * v * (double)r.g[0] + dt * s * (double)r.k[0];
    pose[1] += dt * v * (double)r.g[1] + dt * s * (double)r.k[1];
    pose[2] += dt * v * (double)r.w + dt * s * (double)r.kw;
}

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_TOOLS_GEOM_H */
