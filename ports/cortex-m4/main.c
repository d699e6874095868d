/* Link check of the core for a Cortex-M4F (make arm): the filter state lives in .bss, the core
 * needs nothing from the platform but libm. A real firmware feeds odometry and scans from its
 * drivers; here two fixed samples stand in for them. */
#include "lslam/lslam.h"

_Static_assert(LSLAM_MAX_PARTICLES == 16 && LSLAM_MAX_LANDMARKS == 128, "firmware configuration");

static lslam_filter_t g_filter; /* the whole SLAM state: see `arm-none-eabi-size` for its footprint */

int main(void)
{
    lslam_params_t prm;
    lslam_params_default(&prm, LSLAM_FILTER_LSLAM);
    prm.n_particles = 16;
    prm.active_slots = 12;
    const lslam_pose_t start = {0.0f, 0.0f, 0.0f};
    if (lslam_init(&g_filter, &prm, &start, 1u) != LSLAM_OK) {
        return 1;
    }
    const lslam_obs_t obs[2] = {{10.0f, 0.2f, LSLAM_ID_UNKNOWN}, {14.0f, -0.3f, LSLAM_ID_UNKNOWN}};
    int64_t t_us = 0;
    for (;;) {
        (void)lslam_control(&g_filter, t_us, 3.0f, 0.01f);
        t_us += 25000;
        if ((t_us % 200000) == 0) {
            (void)lslam_observe(&g_filter, t_us, obs, 2u, (lslam_step_report_t *)0);
        }
    }
}
