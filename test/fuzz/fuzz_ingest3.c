/* libFuzzer: the 6-DoF filter's ingest API driven by any stream of samples (controls, spherical
 * scans, point scans; values taken raw from the bytes: NaN, infinities, huge, denormal; times back
 * and forth), every variant (bounded and exact L-SLAM with or without the rotation proposal,
 * FastSLAM 1.0 and 2.0), both vehicles, known or unknown association (sampled or at the mean).
 * Invariants after every sample: the estimate is finite and its rotation orthonormal, the weights
 * are normalised after an accepted scan (the heaviest 0, none positive), every particle's position
 * and every landmark finite with non-negative variances, every call counted once (accepted or
 * refused), faults at most one per particle and scan.
 * Its findings, each fixed and kept in test/fuzz/regressions/ingest3: a range of ~1e-38 m whose
 * first-order covariance underflowed (min_obs_range_m); a point covariance of ~1e-23 m^2 whose
 * landmark lost its variance to rounding (min_point_sigma_m, and the check after every particle's
 * scan: negative variances set to 0, non-finite values fault the particle); an elevation of
 * -1.6e30 rad whose innovation turned FastSLAM 2.0's pose by 1e29 rad (the angles' domains); a
 * straight flight of FastSLAM 2.0 whose pose variance across the motion, ~0, the float product
 * Phi S Phi^T rounded to -8e-45 m^2 (the motion's floor at 0, counted in psd_repairs). */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "lslam/filter3.h"

#include "fuzz_bytes.h"

static lslam3_filter_t g_f;

/* a mean and a packed 3x3 covariance: finite, the variances non-negative */
static int cov_ok(const float m[3], const float P[6])
{
    int ok = isfinite(m[0]) && isfinite(m[1]) && isfinite(m[2]);
    for (int q = 0; q < 6; q++) ok = ok && isfinite(P[q]);
    return ok && P[0] >= 0.0f && P[3] >= 0.0f && P[5] >= 0.0f;
}

static void check(const lslam3_filter_t *f, int after_scan, uint32_t calls)
{
    float p[3], R[9];
    if (lslam3_estimate(f, p, R) != LSLAM_OK) abort();
    for (int i = 0; i < 3; i++)
        if (!isfinite(p[i])) abort();
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            const float d = R[a] * R[b] + R[3 + a] * R[3 + b] + R[6 + a] * R[6 + b] - (a == b ? 1.0f : 0.0f);
            if (!(fabsf(d) < 1e-3f)) abort();
        }
    float mx = -INFINITY;
    for (uint16_t i = 0; i < f->prm.n_particles; i++) {
        const float lw = lslam3_log_weight(f, i);
        if (lw > 0.0f) abort();
        mx = fmaxf(mx, lw);
        float pp[3], Pp[6], Rp[9];
        if (lslam3_particle_pose(f, i, pp, Pp, Rp) != LSLAM_OK || !cov_ok(pp, Pp)) abort();
        for (uint16_t l = 0; l < lslam3_landmark_count(f, i); l++) {
            float m[3], P[6];
            if (lslam3_landmark_get(f, i, l, m, P, NULL) != LSLAM_OK || !cov_ok(m, P)) abort();
        }
    }
    if (after_scan && mx != 0.0f) abort();
    const lslam3_counters_t *c = lslam3_counters(f);
    if (c->new_landmarks < lslam3_landmark_count(f, 0) && c->scans > 0 && f->prm.n_particles == 1) abort();
    /* every call is accepted (a control or a scan) or refused and counted; faults at most one per
     * particle and scan */
    if (c->controls + c->scans + c->rejected_inputs != calls) abort();
    if (c->numeric_faults > c->scans * f->prm.n_particles) abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 3) return 0;
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    static const lslam_filter_kind_t kinds[4] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_EXACT, LSLAM_FILTER_FASTSLAM1,
                                                 LSLAM_FILTER_FASTSLAM2};
    prm.kind = kinds[data[0] % 4u];
    prm.rotation_proposal = (uint8_t)((data[0] >> 2) & 1u);
    prm.known_association = (uint8_t)((data[0] >> 3) & 1u);
    prm.motion = (uint32_t)((data[0] >> 4) & 1u);
    prm.sampled_association = (uint8_t)((data[0] >> 5) & 1u);
    prm.n_particles = (uint16_t)(1u + data[1] % 6u);
    prm.active_slots = (uint16_t)(1u + data[2] % LSLAM3_MAX_ACTIVE);
    prm.active_window = (uint16_t)(data[2] >> 6);
    const float p0[3] = {0, 0, 0};
    const float R0[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    if (lslam3_init(&g_f, &prm, p0, R0, 7) != LSLAM_OK) abort();
    const uint8_t *p = data + 3;
    const uint8_t *end = data + size;
    int64_t t = 0;
    uint32_t calls = 0;
    while (p + 3 <= end) {
        calls++;
        const uint8_t op = *p++;
        int16_t dt;
        memcpy(&dt, p, 2);
        p += 2;
        t += (int64_t)dt * 1000;
        lslam_status_t st;
        const uint16_t n = (uint16_t)((op / 3) % 7);
        if (op % 3 == 0) {
            float u[6];
            for (int i = 0; i < 6; i++) u[i] = i < (prm.motion == LSLAM3_MOTION_AIRPLANE ? 3 : 6) ? take_f(&p, end) : 0.0f;
            st = lslam3_control(&g_f, t, u);
            check(&g_f, 0, calls);
        } else if (op % 3 == 1) {
            lslam3_obs_t o[6];
            for (uint16_t k = 0; k < n; k++) {
                o[k].range_m = take_f(&p, end);
                o[k].az_rad = take_f(&p, end);
                o[k].el_rad = take_f(&p, end);
                o[k].id = (uint32_t)(k % 3u);
            }
            st = lslam3_observe(&g_f, t, o, n, NULL);
            check(&g_f, st == LSLAM_OK, calls);
        } else {
            lslam3_point_t q[6];
            for (uint16_t k = 0; k < n; k++) {
                for (int i = 0; i < 3; i++) q[k].z[i] = take_f(&p, end);
                const float s = take_f(&p, end);
                const float Q[6] = {s, 0.0f, 0.0f, s, 0.0f, s};
                memcpy(q[k].Q, Q, sizeof(Q));
                q[k].id = LSLAM_ID_UNKNOWN;
            }
            st = lslam3_observe_points(&g_f, t, q, n, NULL);
            check(&g_f, st == LSLAM_OK, calls);
        }
        (void)st;
    }
    return 0;
}
