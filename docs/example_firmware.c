/* A firmware-style program against the installed library (README, "Build against the installed
 * library"): static state, samples pushed into the runner, the estimate read back. No allocation.
 *   cc example_firmware.c $(pkg-config --cflags --libs lslam) -o example */
#include <stdio.h>

#include <lslam/lslam.h>
#include <lslam/runner.h>

static lslam_filter_t g_filter; /* the whole SLAM state, in .bss */
static lslam_runner_t g_runner; /* orders the two sensors' samples */

int main(void)
{
    lslam_params_t prm;
    lslam_params_default(&prm, LSLAM_FILTER_LSLAM);
    prm.n_particles = 10;
    const lslam_pose_t start = {0.0f, 0.0f, 0.0f};
    lslam_status_t st = lslam_init(&g_filter, &prm, &start, 1u);
    if (st == LSLAM_OK) st = lslam_runner_init(&g_runner, &g_filter, 50000);
    if (st != LSLAM_OK) { /* e.g. LSLAM_ERR_BUILD: compiled with other capacities than the library */
        fprintf(stderr, "example: %s\n", lslam_status_str(st));
        return 1;
    }
    /* a straight drive at 2 m/s past a landmark 20 m ahead: odometry at 40 Hz, a scan at 5 Hz */
    unsigned refused = 0; /* pushes the runner refused (late, duplicate, full: its counters say which) */
    for (int64_t t = 0; t <= 2000000; t += 25000) {
        refused += lslam_runner_push_odometry(&g_runner, t, 2.0f, 0.0f) != LSLAM_OK;
        if (t % 200000 == 0) {
            const float x = 2.0f * (float)t * 1e-6f + 3.78f; /* the laser, 3.78 m ahead of the rear axle */
            const lslam_obs_t obs = {20.0f - x, 0.0f, LSLAM_ID_UNKNOWN};
            refused += lslam_runner_push_scan(&g_runner, t, &obs, 1) != LSLAM_OK;
        }
        lslam_runner_event_t ev;
        while (lslam_runner_next(&g_runner, &ev) == 1) {
            if (ev.kind == LSLAM_SAMPLE_SCAN && (ev.status != LSLAM_OK || (ev.rep.faults & LSLAM_STEP_NUMERIC_FAULT))) {
                refused++; /* a firmware raises its fault flag here */
            }
        }
    }
    while (lslam_runner_drain(&g_runner, NULL) == 1) {
    }
    lslam_pose_t p;
    if (lslam_estimate(&g_filter, &p, NULL) != LSLAM_OK) return 1;
    printf("pose %.2f %.2f %.3f, %u landmarks, %u scans\n", (double)p.x_m, (double)p.y_m, (double)p.phi_rad,
           lslam_landmark_count(&g_filter, lslam_best_particle(&g_filter)), lslam_counters(&g_filter)->scans);
    return refused == 0 ? 0 : 1;
}
