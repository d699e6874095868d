/* Link check of the core for a Cortex-M4F (make arm): the filter state lives in .bss, the core
 * needs nothing from the platform but libm. A real firmware feeds odometry and laser scans from
 * its drivers; here fixed samples stand in for them, and the scan goes through the core's tree
 * detector as onboard (the detector scratch, 3 972 bytes, is in .bss too). */
#include "lslam/detect.h"
#include "lslam/lslam.h"
#include "lslam/runner.h"

_Static_assert(LSLAM_MAX_PARTICLES == 16 && LSLAM_MAX_LANDMARKS == 128, "firmware configuration");
_Static_assert(LSLAM_DENSE_DIM == 27, "lslam_user_config.h says a 26 x 26 dense covariance (27 with the deviation)");

static lslam_filter_t g_filter; /* the whole SLAM state: see `arm-none-eabi-size` for its footprint */
static lslam_runner_t g_runner; /* orders the samples of the two sensors (the host tools' path too) */
static lslam_detect_scratch_t g_detect;
static uint16_t g_scan[361]; /* raw SICK words: range in cm in the low 13 bits, 8191 = no return */
static volatile uint32_t g_refused; /* pushes the runner refused (late, duplicate, full: its counters say which) */

int main(void)
{
    lslam_params_t prm;
    lslam_params_default(&prm, LSLAM_FILTER_LSLAM);
    prm.n_particles = 16;
    prm.active_slots = 12;
    prm.max_updates = 10; /* bounded work per step: include/lslam/filter.h */
    const lslam_pose_t start = {0.0f, 0.0f, 0.0f};
    if (lslam_init(&g_filter, &prm, &start, 1u) != LSLAM_OK ||
        lslam_runner_init(&g_runner, &g_filter, 50000) != LSLAM_OK) {
        return 1;
    }
    const lslam_scan_format_t fmt = lslam_scan_format_acfr();
    lslam_tree_params_t tp;
    lslam_tree_params_default(&tp);
    for (int i = 0; i < 361; i++) {
        g_scan[i] = (i >= 170 && i < 174) ? 1000u : 8191u; /* a trunk 10 m ahead */
    }
    lslam_feature_t feat[LSLAM_MAX_OBS];
    lslam_obs_t obs[LSLAM_MAX_OBS];
    int64_t t_us = 0;
    for (;;) {
        if (lslam_runner_push_odometry(&g_runner, t_us, 3.0f, 0.01f) != LSLAM_OK) {
            g_refused++;
        }
        t_us += 25000;
        if ((t_us % 200000) == 0) {
            uint16_t n = 0;
            if (lslam_detect_trees(&fmt, &tp, g_scan, 361u, &g_detect, feat, LSLAM_MAX_OBS, &n, 0) != LSLAM_OK) {
                n = 0;
            }
            for (uint16_t k = 0; k < n; k++) {
                obs[k].range_m = feat[k].range_m;
                obs[k].bearing_rad = feat[k].bearing_rad;
                obs[k].id = LSLAM_ID_UNKNOWN;
            }
            if (lslam_runner_push_scan(&g_runner, t_us, obs, n) != LSLAM_OK) {
                g_refused++;
            }
        }
        lslam_runner_event_t ev;
        while (lslam_runner_next(&g_runner, &ev) == 1) {
            /* a firmware publishes the estimate after each scan event here */
        }
    }
}
