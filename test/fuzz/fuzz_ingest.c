/* libFuzzer: the core's ingest API driven by any stream of samples (odometry, aided odometry,
 * scans; every filter kind, the car or the rate model, sampled association on or off; values
 * taken raw from the bytes: NaN, infinities, huge, denormal; times back and forth) through the
 * runner. Invariants after every sample: the estimate is finite, the weights are normalised after
 * a scan (the heaviest particle's log weight 0, none positive), every particle's own position
 * covariance is finite with a non-negative diagonal, and the counters agree. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "lslam/lslam.h"
#include "lslam/runner.h"

#include "fuzz_bytes.h"

static lslam_filter_t g_f;
static lslam_runner_t g_r;

static void check(const lslam_filter_t *f, int after_scan)
{
    lslam_pose_t e;
    float cov[3];
    if (lslam_estimate(f, &e, cov) != LSLAM_OK || !isfinite(e.x_m) || !isfinite(e.y_m) || !isfinite(e.phi_rad) ||
        !isfinite(cov[0]) || !isfinite(cov[2]))
        abort();
    float mx = -INFINITY;
    for (uint16_t i = 0; i < f->prm.n_particles; i++) {
        if (f->pf.logw[i] > 0.0f) abort();
        mx = fmaxf(mx, f->pf.logw[i]);
        float pc[3];
        if (lslam_particle_pos_cov(f, i, pc) != LSLAM_OK || !isfinite(pc[0]) || !isfinite(pc[1]) || !isfinite(pc[2]) ||
            pc[0] < 0.0f || pc[2] < 0.0f)
            abort();
    }
    if (after_scan && mx != 0.0f) abort();
    const lslam_counters_t *c = lslam_counters(f);
    if (c->out_of_limits > c->rejected_inputs) abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 2) return 0;
    lslam_params_t prm;
    lslam_params_default(&prm, (lslam_filter_kind_t)(data[0] % LSLAM_FILTER_COUNT));
    prm.n_particles = (uint16_t)(1u + data[1] % 8u);
    /* bit 3 of the second byte: the car (steering) or the rate model (v, omega), sensor ahead */
    prm.vehicle = (data[1] & 8u) ? lslam_vehicle_rate(0.5f, 0.2f) : lslam_car_bicycle(2.5f);
    /* bit 4: sampled association (L-SLAM under unknown association) */
    prm.sampled_association = (uint8_t)((data[1] >> 4) & 1u);
    const lslam_pose_t s0 = {0, 0, 0};
    if (lslam_init(&g_f, &prm, &s0, 7) != LSLAM_OK || lslam_runner_init(&g_r, &g_f, 0) != LSLAM_OK) abort();
    const uint8_t *p = data + 2;
    const uint8_t *end = data + size;
    int64_t t = 0;
    uint32_t scans_ok = 0;
    while (p + 3 <= end) {
        const uint8_t op = *p++;
        int16_t dt;
        memcpy(&dt, p, 2);
        p += 2;
        t += (int64_t)dt * 1000;
        lslam_status_t st;
        if (op % 3 == 2) {
            lslam_obs_t o[8];
            const uint16_t n = (uint16_t)((op / 3) % 9);
            for (uint16_t k = 0; k < n; k++) {
                o[k].range_m = take_f(&p, end);
                o[k].bearing_rad = take_f(&p, end);
                o[k].id = LSLAM_ID_UNKNOWN;
            }
            st = lslam_observe(&g_f, t, o, n, NULL);
            if (st == LSLAM_OK) scans_ok++;
            check(&g_f, st == LSLAM_OK);
        } else {
            const float v = take_f(&p, end);
            const float s = take_f(&p, end);
            if (op % 3 == 1) {
                st = lslam_runner_push_odometry_aided(&g_r, t, v, s, take_f(&p, end));
            } else {
                st = lslam_runner_push_odometry(&g_r, t, v, s);
            }
            while (lslam_runner_next(&g_r, NULL) == 1) {
            }
            check(&g_f, 0);
        }
        (void)st;
    }
    if (lslam_counters(&g_f)->scans != scans_ok) abort();
    return 0;
}
