/* libFuzzer: the 6-DoF LCM decoders (controls3_t, features3d_t, points3d_t) on any packet, and
 * what they accept through the 6-DoF pipeline into the runner and a small rigid-body filter; the
 * map decoder (map_t, either dimension) and what it gives through the map format into a filter.
 * Invariants: no crash or sanitizer report; a decoded message's counts are inside its buffers;
 * the filter's estimate stays finite; a decoded map encodes, and one the map reader passes starts
 * a fresh 6-DoF filter. The first byte picks the type; the fingerprint is put in front so that
 * the fuzzer reaches the fields. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "lcm/lcm_msgs.h"
#include "lslam_msg_controls3_t.h"
#include "lslam_msg_features3d_t.h"
#include "lslam_msg_map_t.h"
#include "lslam_msg_points3d_t.h"
#include "pipeline.h"

static lslam3_filter_t g_f;
static lslam3_runner_t g_r;
static lslam3_pipeline_t g_p;
static lslam_controls3_msg_t g_c;
static lslam_features3d_msg_t g_feat;
static lslam_points3d_msg_t g_pts;
static uint8_t g_buf[1 << 16];
static lslam3_filter_t g_fm;
static lslam_map_landmark_t g_rows[LSLAM_MAX_LANDMARKS > LSLAM3_MAX_LANDMARKS ? LSLAM_MAX_LANDMARKS : LSLAM3_MAX_LANDMARKS];
static uint8_t g_map[LSLAM_MAP_HEADER_BYTES + LSLAM_MAP_RECORD3_BYTES * (sizeof(g_rows) / sizeof(g_rows[0]))];

/* map_t of dimension dim: decoded within its rows, encoded, and (6-DoF, passed) a filter on it */
static void map_in(const uint8_t *b, size_t n, uint8_t dim)
{
    const uint16_t cap = (uint16_t)(dim == 3u ? LSLAM3_MAX_LANDMARKS : LSLAM_MAX_LANDMARKS);
    uint16_t k = 0xffffu;
    int64_t t = 0;
    if (lslam_lcm_decode_map(b, n, dim, g_rows, cap, &k, &t) != LSLAM_LCM_OK) return;
    if (k > cap) abort();
    size_t len = 0;
    if (lslam_map_encode(dim, g_rows, k, g_map, sizeof(g_map), &len) != LSLAM_OK) abort();
    if (dim != 3u || lslam_map_check(g_map, len, NULL, NULL) != LSLAM_OK) return;
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.n_particles = 2;
    const float p0[3] = {0, 0, 0}, R0[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    if (lslam3_init(&g_fm, &prm, p0, R0, 1) != LSLAM_OK || lslam3_map_load(&g_fm, g_map, len, NULL) != LSLAM_OK ||
        lslam3_landmark_count(&g_fm, 1) != k)
        abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size > sizeof(g_buf) - 8) return 0;
    if (g_f.initialised == 0u) {
        lslam3_params_t prm;
        lslam3_params_default(&prm);
        prm.motion = LSLAM3_MOTION_RIGID;
        prm.n_particles = 4;
        const float p0[3] = {0, 0, 0}, R0[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        if (lslam3_init(&g_f, &prm, p0, R0, 1) != LSLAM_OK || lslam3_runner_init(&g_r, &g_f, 0) != LSLAM_OK) abort();
        lslam3_pipeline_init(&g_p, &g_r);
    }
    const unsigned kind = data[0] % 5u;
    const int64_t h = kind == 0   ? __lslam_msg_controls3_t_get_hash()
                      : kind == 1 ? __lslam_msg_features3d_t_get_hash()
                      : kind == 2 ? __lslam_msg_points3d_t_get_hash()
                                  : __lslam_msg_map_t_get_hash();
    for (int b = 0; b < 8; b++) g_buf[b] = (uint8_t)((uint64_t)h >> (56 - 8 * b));
    memcpy(g_buf + 8, data + 1, size - 1);
    const size_t n = size - 1 + 8;
    if (kind == 0) {
        if (lslam_lcm_decode_controls3(g_buf, n, &g_c) == LSLAM_LCM_OK) (void)lslam3_pipeline_controls(&g_p, &g_c);
    } else if (kind == 1) {
        if (lslam_lcm_decode_features3d(g_buf, n, &g_feat) == LSLAM_LCM_OK) {
            if (g_feat.n > LSLAM_LCM_MAX_FEATURES) abort();
            (void)lslam3_pipeline_features3d(&g_p, &g_feat);
        }
    } else if (kind == 2) {
        if (lslam_lcm_decode_points3d(g_buf, n, &g_pts) == LSLAM_LCM_OK) {
            if (g_pts.n > LSLAM_LCM_MAX_FEATURES) abort();
            (void)lslam3_pipeline_points3d(&g_p, &g_pts);
        }
    } else {
        map_in(g_buf, n, kind == 3 ? 2u : 3u);
    }
    /* the plain decoders on the raw bytes too (no fingerprint help) */
    (void)lslam_lcm_decode_controls3(data, size, &g_c);
    (void)lslam_lcm_decode_features3d(data, size, &g_feat);
    (void)lslam_lcm_decode_points3d(data, size, &g_pts);
    while (lslam3_runner_next(&g_r, NULL) == 1) {
    }
    float p[3], R[9];
    if (lslam3_estimate(&g_f, p, R) != LSLAM_OK || !isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2])) abort();
    for (int i = 0; i < 9; i++) {
        if (!isfinite(R[i])) abort();
    }
    return 0;
}
