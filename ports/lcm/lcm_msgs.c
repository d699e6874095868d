/* Fixed-memory LCM decoders (lcm_msgs.h), with lcm's own core-type helpers and fingerprints. */
#include "lcm_msgs.h"

#include <lcm/lcm_coretypes.h>

#include "lslam_msg_controls3_t.h"
#include "lslam_msg_features3d_t.h"
#include "lslam_msg_features_t.h"
#include "lslam_msg_points3d_t.h"
#include "lslam_msg_planar_lidar_t.h"

const char *lslam_lcm_str(lslam_lcm_result_t r)
{
    switch (r) {
    case LSLAM_LCM_OK: return "ok";
    case LSLAM_LCM_SHORT: return "the packet ends inside the message";
    case LSLAM_LCM_TYPE: return "not this message type (fingerprint)";
    case LSLAM_LCM_TOO_MANY: return "a count is negative or beyond the fixed buffer";
    case LSLAM_LCM_TRAILING: return "bytes after the message";
    case LSLAM_LCM_MISMATCH: return "intensities neither 0 nor one per range";
    default: return "unknown";
    }
}

/* decode `count` elements at *pos; -1 when the packet ends first */
#define TAKE(fn, dst, count)                                                                       \
    do {                                                                                           \
        const int r_ = fn(buf, pos, max - pos, (dst), (count));                                        \
        if (r_ < 0) return LSLAM_LCM_SHORT;                                                        \
        pos += r_;                                                                                 \
    } while (0)

static lslam_lcm_result_t check_hash(const void *buf, int *pos, int max, int64_t want)
{
    int64_t h;
    if (__int64_t_decode_array(buf, *pos, max - *pos, &h, 1) < 0) return LSLAM_LCM_SHORT;
    *pos += 8;
    return h == want ? LSLAM_LCM_OK : LSLAM_LCM_TYPE;
}

lslam_lcm_result_t lslam_lcm_decode_lidar(const void *buf, size_t n, lslam_lidar_msg_t *m)
{
    if (n > (size_t)INT32_MAX) return LSLAM_LCM_TRAILING;
    const int max = (int)n;
    int pos = 0;
    const lslam_lcm_result_t hr = check_hash(buf, &pos, max, __lslam_msg_planar_lidar_t_get_hash());
    if (hr != LSLAM_LCM_OK) return hr;
    int32_t nr, ni;
    TAKE(__int64_t_decode_array, &m->utime, 1);
    TAKE(__int32_t_decode_array, &nr, 1);
    if (nr < 0 || nr > LSLAM_MAX_BEAMS) return LSLAM_LCM_TOO_MANY;
    TAKE(__float_decode_array, m->ranges, nr);
    TAKE(__int32_t_decode_array, &ni, 1);
    if (ni < 0 || ni > LSLAM_MAX_BEAMS) return LSLAM_LCM_TOO_MANY;
    if (ni != 0 && ni != nr) return LSLAM_LCM_MISMATCH;
    TAKE(__float_decode_array, m->intensities, ni);
    TAKE(__float_decode_array, &m->rad0, 1);
    TAKE(__float_decode_array, &m->radstep, 1);
    if (pos != max) return LSLAM_LCM_TRAILING;
    m->n = (uint16_t)nr;
    m->n_int = (uint16_t)ni;
    return LSLAM_LCM_OK;
}

lslam_lcm_result_t lslam_lcm_decode_features(const void *buf, size_t n, lslam_features_msg_t *m)
{
    if (n > (size_t)INT32_MAX) return LSLAM_LCM_TRAILING;
    const int max = (int)n;
    int pos = 0;
    const lslam_lcm_result_t hr = check_hash(buf, &pos, max, __lslam_msg_features_t_get_hash());
    if (hr != LSLAM_LCM_OK) return hr;
    int32_t nf;
    TAKE(__int64_t_decode_array, &m->utime, 1);
    TAKE(__int32_t_decode_array, &nf, 1);
    if (nf < 0 || nf > LSLAM_LCM_MAX_FEATURES) return LSLAM_LCM_TOO_MANY;
    TAKE(__float_decode_array, m->range, nf);
    TAKE(__float_decode_array, m->bearing, nf);
    TAKE(__float_decode_array, m->size, nf);
    if (pos != max) return LSLAM_LCM_TRAILING;
    m->n = (uint16_t)nf;
    return LSLAM_LCM_OK;
}

lslam_lcm_result_t lslam_lcm_decode_controls3(const void *buf, size_t n, lslam_controls3_msg_t *m)
{
    if (n > (size_t)INT32_MAX) return LSLAM_LCM_TRAILING;
    const int max = (int)n;
    int pos = 0;
    const lslam_lcm_result_t hr = check_hash(buf, &pos, max, __lslam_msg_controls3_t_get_hash());
    if (hr != LSLAM_LCM_OK) return hr;
    TAKE(__int64_t_decode_array, &m->utime, 1);
    TAKE(__float_decode_array, m->velocity, 3);
    TAKE(__float_decode_array, m->rates, 3);
    TAKE(__int8_t_decode_array, &m->aided, 1);
    TAKE(__float_decode_array, m->rotation, 9);
    if (pos != max) return LSLAM_LCM_TRAILING;
    return LSLAM_LCM_OK;
}

lslam_lcm_result_t lslam_lcm_decode_features3d(const void *buf, size_t n, lslam_features3d_msg_t *m)
{
    if (n > (size_t)INT32_MAX) return LSLAM_LCM_TRAILING;
    const int max = (int)n;
    int pos = 0;
    const lslam_lcm_result_t hr = check_hash(buf, &pos, max, __lslam_msg_features3d_t_get_hash());
    if (hr != LSLAM_LCM_OK) return hr;
    int32_t nf;
    TAKE(__int64_t_decode_array, &m->utime, 1);
    TAKE(__int32_t_decode_array, &nf, 1);
    if (nf < 0 || nf > LSLAM_LCM_MAX_FEATURES) return LSLAM_LCM_TOO_MANY;
    TAKE(__float_decode_array, m->range, nf);
    TAKE(__float_decode_array, m->azimuth, nf);
    TAKE(__float_decode_array, m->elevation, nf);
    TAKE(__int32_t_decode_array, m->id, nf);
    if (pos != max) return LSLAM_LCM_TRAILING;
    m->n = (uint16_t)nf;
    return LSLAM_LCM_OK;
}

lslam_lcm_result_t lslam_lcm_decode_points3d(const void *buf, size_t n, lslam_points3d_msg_t *m)
{
    if (n > (size_t)INT32_MAX) return LSLAM_LCM_TRAILING;
    const int max = (int)n;
    int pos = 0;
    const lslam_lcm_result_t hr = check_hash(buf, &pos, max, __lslam_msg_points3d_t_get_hash());
    if (hr != LSLAM_LCM_OK) return hr;
    int32_t nf;
    TAKE(__int64_t_decode_array, &m->utime, 1);
    TAKE(__int32_t_decode_array, &nf, 1);
    if (nf < 0 || nf > LSLAM_LCM_MAX_FEATURES) return LSLAM_LCM_TOO_MANY;
    for (int32_t i = 0; i < nf; i++) { /* lcm's n x 3 array: row by row */
        TAKE(__float_decode_array, m->position[i], 3);
    }
    for (int32_t i = 0; i < nf; i++) {
        TAKE(__float_decode_array, m->covariance[i], 6);
    }
    TAKE(__int32_t_decode_array, m->id, nf);
    if (pos != max) return LSLAM_LCM_TRAILING;
    m->n = (uint16_t)nf;
    return LSLAM_LCM_OK;
}
