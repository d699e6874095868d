/* The 6-DoF firmware test image: a recorded or simulated 3-D drive (the file `lslam convert --log
 * DIR --events F` writes for a 6-DoF log, read through semihosting) through the 6-DoF filter with
 * the firmware's 3-D configuration (ports/cortex-m4/lslam_user_config.h: 16 particles, 12 dense
 * slots, 40 landmarks, 16 observations per scan; the default bounded L-SLAM with the rotation
 * proposal), the estimate printed after every scan: t x y z, the rotation's 9 entries, the
 * heaviest particle's landmark count. The same source is built for the host (make arm-test) and
 * the two outputs compared (test/firmware.sh). On the target each step's SysTick ticks (control
 * and scan) go to steps3.txt (image.h) with what the step did. Observations beyond LSLAM3_MAX_OBS in a scan are left
 * out, as a firmware with this capacity must. */
#include <stdio.h>
#include <string.h>

#include "lslam/filter3.h"
#include "image.h"

/* matched observations a particle updates with per scan (0: all; the firmware's bound on a
 * step's work, docs/RESULTS.md "The 6-DoF step on the target"); -DREPLAY3_MAX_UPDATES=N */
#ifndef REPLAY3_MAX_UPDATES
#define REPLAY3_MAX_UPDATES 0
#endif

static lslam3_filter_t g_filter3;
static lslam3_obs_t g_sph[LSLAM3_MAX_OBS];
static lslam3_point_t g_pts[LSLAM3_MAX_OBS];

int main(void)
{
    FILE *fp = image_open("drive3.bin", "LSEV3");
    uint32_t head[2];
    float h[24];
    if (fp == NULL || !image_read(fp, head, sizeof(head)) || !image_read(fp, h, sizeof(h)) ||
        head[0] > LSLAM3_MOTION_RIGID || head[1] > 1u) {
        printf("error: drive3.bin: no valid header\n");
        return 2;
    }
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.motion = head[0];
    prm.n_particles = LSLAM_MAX_PARTICLES;
    prm.active_slots = LSLAM3_MAX_ACTIVE;
    prm.max_updates = REPLAY3_MAX_UPDATES;
    for (int i = 0; i < 3; i++) {
        prm.sigma_v_mps[i] = h[12 + i];
        prm.sigma_w_rps[i] = h[15 + i];
    }
    prm.sigma_range_m = h[18];
    prm.sigma_az_rad = h[19];
    prm.sigma_el_rad = h[20];
    prm.max_obs_range_m = h[21];
    prm.gate_chi2 = h[22];
    prm.new_chi2 = h[23];
    if (lslam3_init(&g_filter3, &prm, &h[0], &h[3], 1u) != LSLAM_OK) {
        printf("error: the filter refused its set-up\n");
        return 2;
    }
    const int points = head[1] == 1u;
    FILE *steps = image_steps_open("steps3.txt");
    unsigned long scans = 0, refused = 0;
    int64_t t;
    while (image_read(fp, &t, sizeof(t))) {
        float u[6];
        uint16_t n;
        if (!image_read(fp, u, sizeof(u)) || !image_read(fp, &n, sizeof(n))) {
            return 3;
        }
        uint16_t kept = 0;
        for (uint16_t k = 0; k < n; k++) {
            float o[9];
            if (!image_read(fp, o, (points ? 9u : 3u) * sizeof(float))) {
                return 3;
            }
            if (kept == LSLAM3_MAX_OBS) {
                continue;
            }
            if (points) {
                memcpy(g_pts[kept].z, o, 3 * sizeof(float));
                memcpy(g_pts[kept].Q, &o[3], 6 * sizeof(float));
                g_pts[kept].id = LSLAM_ID_UNKNOWN;
            } else {
                g_sph[kept].range_m = o[0];
                g_sph[kept].az_rad = o[1];
                g_sph[kept].el_rad = o[2];
                g_sph[kept].id = LSLAM_ID_UNKNOWN;
            }
            kept++;
        }
        const lslam3_counters_t c0 = *lslam3_counters(&g_filter3);
        const uint32_t t0 = ticks_now();
        lslam_status_t st = lslam3_control(&g_filter3, t, u);
        if (st == LSLAM_OK && n > 0u) {
            st = points ? lslam3_observe_points(&g_filter3, t, g_pts, kept, NULL) : lslam3_observe(&g_filter3, t, g_sph, kept, NULL);
        }
        const uint32_t dt = ticks_since(t0);
        if (st != LSLAM_OK) {
            refused++;
            continue;
        }
        if (steps != NULL) {
            /* the step's ticks and what it did, over the particles: observations used, updates,
             * new landmarks, re-entries, freezes, resampled (0/1) */
            const lslam3_counters_t *c = lslam3_counters(&g_filter3);
            fprintf(steps, "%lu %u %lu %lu %lu %lu %lu\n", (unsigned long)dt, (unsigned)kept,
                    (unsigned long)(c->updates - c0.updates), (unsigned long)(c->new_landmarks - c0.new_landmarks),
                    (unsigned long)(c->reentered - c0.reentered), (unsigned long)(c->frozen - c0.frozen),
                    (unsigned long)(c->resamples - c0.resamples));
        }
        if (n == 0u) {
            continue;
        }
        float p[3];
        float R[9];
        lslam3_estimate(&g_filter3, p, R);
        uint16_t best = 0;
        for (uint16_t i = 1; i < prm.n_particles; i++) {
            if (lslam3_log_weight(&g_filter3, i) > lslam3_log_weight(&g_filter3, best)) {
                best = i;
            }
        }
        printf("%lld %.7g %.7g %.7g", (long long)t, (double)p[0], (double)p[1], (double)p[2]);
        for (int i = 0; i < 9; i++) {
            printf(" %.7g", (double)R[i]);
        }
        printf(" %u\n", (unsigned)lslam3_landmark_count(&g_filter3, best));
        scans++;
    }
    fclose(fp);
    if (steps != NULL) {
        fclose(steps);
    }
    printf("done %lu scans, %lu refused\n", scans, refused);
    return refused != 0;
}
