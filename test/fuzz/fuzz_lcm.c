/* libFuzzer: the LCM decoders on any packet, and what they accept through the pipeline into the
 * runner and a small filter. Invariants: no crash or sanitizer report; a decoded message's counts
 * are inside its buffers; the filter's estimate stays finite. The first byte picks the type; the
 * fingerprint is put in front so that the fuzzer reaches the fields. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "lcm/lcm_msgs.h"
#include "lslam_msg_features_t.h"
#include "lslam_msg_planar_lidar_t.h"
#include "pipeline.h"

static lslam_filter_t g_f;
static lslam_runner_t g_r;
static lslam_pipeline_t g_p;
static lslam_lidar_msg_t g_lidar;
static lslam_features_msg_t g_feat;
static uint8_t g_buf[1 << 16];
static int64_t g_t;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size > sizeof(g_buf) - 8) return 0;
    if (g_f.initialised == 0u) {
        lslam_params_t prm;
        lslam_params_default(&prm, LSLAM_FILTER_LSLAM);
        prm.n_particles = 4;
        const lslam_pose_t s0 = {0, 0, 0};
        if (lslam_init(&g_f, &prm, &s0, 1) != LSLAM_OK || lslam_runner_init(&g_r, &g_f, 0) != LSLAM_OK) abort();
        lslam_pipeline_init(&g_p, &g_f, &g_r, LSLAM_DETECTOR_TREES, 0.01f, 13u);
    }
    const int lidar = (data[0] & 1u) != 0;
    const int64_t h = lidar ? __lslam_msg_planar_lidar_t_get_hash() : __lslam_msg_features_t_get_hash();
    for (int b = 0; b < 8; b++) g_buf[b] = (uint8_t)((uint64_t)h >> (56 - 8 * b));
    memcpy(g_buf + 8, data + 1, size - 1);
    const size_t n = size - 1 + 8;
    g_t += 100000;
    if (lidar) {
        if (lslam_lcm_decode_lidar(g_buf, n, &g_lidar) == LSLAM_LCM_OK) {
            if (g_lidar.n > LSLAM_MAX_BEAMS || (g_lidar.n_int != 0 && g_lidar.n_int != g_lidar.n)) abort();
            (void)lslam_pipeline_lidar(&g_p, &g_lidar, g_t);
        }
    } else if (lslam_lcm_decode_features(g_buf, n, &g_feat) == LSLAM_LCM_OK) {
        if (g_feat.n > LSLAM_LCM_MAX_FEATURES) abort();
        (void)lslam_pipeline_features(&g_p, &g_feat, g_t);
    }
    /* the plain decoders on the raw bytes too (no fingerprint help) */
    (void)lslam_lcm_decode_lidar(data, size, &g_lidar);
    (void)lslam_lcm_decode_features(data, size, &g_feat);
    while (lslam_runner_next(&g_r, NULL) == 1) {
    }
    lslam_pose_t p;
    if (lslam_estimate(&g_f, &p, NULL) != LSLAM_OK || !isfinite(p.x_m) || !isfinite(p.y_m) || !isfinite(p.phi_rad))
        abort();
    return 0;
}
