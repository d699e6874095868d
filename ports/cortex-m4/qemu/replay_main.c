/* The firmware test image: a recorded drive (the file lslam convert --events writes, read through
 * semihosting) through the firmware's path - the runner, then the core - with the firmware
 * configuration (ports/cortex-m4/lslam_user_config.h), the estimate printed after every scan.
 * The same source is built for the host (make arm-test) and the two outputs compared
 * (test/firmware.sh). The core itself uses no stdio: only this test harness does.
 * On the target, each scan step's SysTick ticks (the odometry samples fed since the last scan and
 * the scan) go to steps.txt (image.h: one tick per 40 instructions under -icount shift=0). */
#include <stdio.h>
#include <string.h>

#include "lslam/lslam.h"
#include "lslam/runner.h"
#include "image.h"

static lslam_filter_t g_filter;
static lslam_runner_t g_runner;
static lslam_obs_t g_obs[LSLAM_MAX_OBS];

int main(void)
{
    FILE *fp = image_open("drive.bin", "LSEV2");
    float h[18];
    if (fp == NULL || !image_read(fp, h, sizeof(h))) {
        printf("error: drive.bin: no header\n");
        return 2;
    }
    lslam_params_t prm;
    lslam_params_default(&prm, LSLAM_FILTER_LSLAM);
    prm.n_particles = LSLAM_MAX_PARTICLES;
    prm.active_slots = LSLAM_MAX_ACTIVE;
    prm.vehicle.L_m = h[3];
    prm.vehicle.H_m = h[4];
    prm.vehicle.a_m = h[5];
    prm.vehicle.b_m = h[6];
    prm.sigma_v_mps = h[7];
    prm.sigma_steer_rad = h[8];
    prm.sigma_range_m = h[9];
    prm.sigma_bearing_rad = h[10];
    prm.max_range_m = h[11];
    prm.fov_rad = h[12];
    prm.gate_chi2 = h[13];
    prm.new_chi2 = h[14];
    const unsigned rule = (unsigned)h[15]; /* retire x 65536 + promote x 256 + delete (exact in a float) */
    if (rule / 256u % 256u > 0u) {
        prm.promote_hits = (uint8_t)(rule / 256u % 256u);
        prm.delete_misses = (uint8_t)(rule % 256u);
    }
    prm.retire_misses = (uint8_t)(rule / 65536u);
    if (h[16] >= 1.0f) { /* the band's new landmarks: their freshness and separation */
        prm.band_new_scans = (uint8_t)h[16];
        prm.band_new_sep_m = h[17];
    }
    const lslam_pose_t start = {h[0], h[1], h[2]};
    if (lslam_init(&g_filter, &prm, &start, 1u) != LSLAM_OK || lslam_runner_init(&g_runner, &g_filter, 50000) != LSLAM_OK) {
        printf("error: the filter refused its set-up\n");
        return 2;
    }
    unsigned long scans = 0, refused = 0;
    FILE *steps = image_steps_open("steps.txt");
    unsigned long step_ticks = 0;
    int kind;
    while ((kind = fgetc(fp)) != EOF) {
        int64_t t;
        if (!image_read(fp, &t, sizeof(t))) return 3;
        if (kind == 'C') {
            float v, s;
            if (!image_read(fp, &v, 4) || !image_read(fp, &s, 4)) return 3;
            if (lslam_runner_push_odometry(&g_runner, t, v, s) != LSLAM_OK) refused++;
        } else if (kind == 'O') {
            uint16_t n;
            if (!image_read(fp, &n, 2)) return 3;
            uint16_t kept = 0;
            for (uint16_t k = 0; k < n; k++) {
                float rb[2];
                if (!image_read(fp, rb, sizeof(rb))) return 3;
                if (kept < LSLAM_MAX_OBS) {
                    g_obs[kept].range_m = rb[0];
                    g_obs[kept].bearing_rad = rb[1];
                    g_obs[kept].id = LSLAM_ID_UNKNOWN;
                    kept++;
                }
            }
            if (lslam_runner_push_scan(&g_runner, t, g_obs, kept) != LSLAM_OK) refused++;
        } else {
            return 3;
        }
        lslam_runner_event_t ev;
        for (;;) {
            const uint32_t t0 = ticks_now();
            const int fed = lslam_runner_next(&g_runner, &ev);
            step_ticks += ticks_since(t0);
            if (!fed) break;
            if (ev.status != LSLAM_OK) refused++;
            if (ev.kind == LSLAM_SAMPLE_SCAN && steps != NULL) {
                fprintf(steps, "%lu\n", step_ticks);
            }
            if (ev.kind == LSLAM_SAMPLE_SCAN) {
                step_ticks = 0;
            }
            if (ev.kind == LSLAM_SAMPLE_SCAN && ev.status == LSLAM_OK) {
                lslam_pose_t p;
                lslam_estimate(&g_filter, &p, NULL);
                printf("%lld %.7g %.7g %.7g %u\n", (long long)ev.t_us, (double)p.x_m, (double)p.y_m, (double)p.phi_rad,
                       (unsigned)lslam_landmark_count(&g_filter, lslam_best_particle(&g_filter)));
                scans++;
            }
        }
    }
    while (lslam_runner_drain(&g_runner, NULL) == 1) {
    }
    fclose(fp);
    if (steps != NULL) {
        fclose(steps);
    }
    printf("done %lu scans, %lu refused\n", scans, refused);
    return refused != 0;
}
