/* Host-side geometry shared by the tools (C and C++): angle wrapping in double, and dead
 * reckoning with the core's car model. */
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

/* dead reckoning: pose (x, y, phi) moved by dt seconds at the measured controls (v, s) with the
 * core's car model (lslam_car_rates; steering clamped to its range), the integration in
 * double. Not wrapped. */
static inline void geom_dr_step(const lslam_car_t *car, double pose[3], double v, double s, double dt)
{
    if (s > LSLAM_MAX_STEER_RAD) s = LSLAM_MAX_STEER_RAD;
    if (s < -LSLAM_MAX_STEER_RAD) s = -LSLAM_MAX_STEER_RAD;
    float g[2];
    float w;
    if (lslam_car_rates(car, (float)pose[2], (float)s, g, &w, (float *)0) != LSLAM_OK) {
        return; /* a car the filter refuses too */
    }
    pose[0] += dt * v * (double)g[0];
    pose[1] += dt * v * (double)g[1];
    pose[2] += dt * v * (double)w;
}

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_TOOLS_GEOM_H */
