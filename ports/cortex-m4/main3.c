/* Link check of the 6-DoF filter for a Cortex-M4F (make arm): the documented 3-D configuration
 * of lslam_user_config.h - 16 particles, 12 landmarks in each particle's dense filter (a 39 x 39
 * covariance), 16 observations per scan - its state in .bss, nothing from the platform but libm.
 * A real firmware feeds its IMU or odometry and its point sensor here; fixed samples stand in. */
#include "lslam/filter3.h"

_Static_assert(LSLAM_MAX_PARTICLES == 16 && LSLAM3_MAX_ACTIVE == 12 && LSLAM3_MAX_OBS == 16,
               "firmware 3-D configuration");
_Static_assert(LSLAM3_DENSE_DIM == 42, "lslam_user_config.h and main3.c say a 39 x 39 dense covariance (42 with the deviation)");

static lslam3_filter_t g_filter3; /* the whole 6-DoF state: see `make arm` for its footprint */
static volatile uint32_t g_refused; /* samples the filter refused (its counters say why) */

int main(void)
{
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.n_particles = 16;
    const float p0[3] = {0.0f, 0.0f, 0.0f};
    const float R0[9] = {1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f};
    if (lslam3_init(&g_filter3, &prm, p0, R0, 1u) != LSLAM_OK) {
        return 1;
    }
    lslam3_point_t pts[2] = {{{2.0f, 0.3f, 0.1f}, {0.01f, 0.0f, 0.0f, 0.01f, 0.0f, 0.01f}, LSLAM_ID_UNKNOWN},
                             {{1.5f, -0.4f, 0.2f}, {0.01f, 0.0f, 0.0f, 0.01f, 0.0f, 0.01f}, LSLAM_ID_UNKNOWN}};
    const float u[6] = {0.3f, 0.0f, 0.0f, 0.0f, 0.0f, 0.05f};
    int64_t t_us = 0;
    for (;;) {
        if (lslam3_control(&g_filter3, t_us, u) != LSLAM_OK || lslam3_observe_points(&g_filter3, t_us, pts, 2u, NULL) != LSLAM_OK) {
            g_refused++;
        }
        float p[3];
        float R[9];
        (void)lslam3_estimate(&g_filter3, p, R); /* a firmware publishes the estimate here */
        t_us += 50000;
    }
}
