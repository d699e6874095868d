/* Fixed-memory LCM decoders (lcm_msgs.h), with lcm's own core-type helpers and fingerprints. */
#include "lcm_msgs.h"

#include <lcm/lcm_coretypes.h>
#include <math.h>

#include "lslam_msg_controls3_t.h"
#include "lslam_msg_features3d_t.h"
#include "lslam_msg_features_t.h"
#include "lslam_msg_map_t.h"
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
    case LSLAM_LCM_RANGE: return "a value beyond its field's range";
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

/* a decoder's start: the packet's length bounded, the fingerprint the type's, then its utime */
#define BEGIN(want, utime)                                                                         \
    if (n > (size_t)INT32_MAX) return LSLAM_LCM_TRAILING;                                          \
    const int max = (int)n;                                                                        \
    int pos = 0;                                                                                   \
    {                                                                                              \
        const lslam_lcm_result_t hr_ = check_hash(buf, &pos, max, (want));                        \
        if (hr_ != LSLAM_LCM_OK) return hr_;                                                       \
    }                                                                                              \
    TAKE(__int64_t_decode_array, (utime), 1)

/* a count read and bounded by cap (negative or beyond: LSLAM_LCM_TOO_MANY); var is the name
 * it declares (not an expression to parenthesise) */
/* NOLINTBEGIN(bugprone-macro-parentheses) */
#define COUNT(var, cap)                                                                            \
    int32_t var;                                                                                   \
    TAKE(__int32_t_decode_array, &var, 1);                                                         \
    if (var < 0 || var > (cap)) return LSLAM_LCM_TOO_MANY
/* NOLINTEND(bugprone-macro-parentheses) */

/* the packet ends where the message does */
#define END() if (pos != max) return LSLAM_LCM_TRAILING

lslam_lcm_result_t lslam_lcm_decode_lidar(const void *buf, size_t n, lslam_lidar_msg_t *m)
{
    BEGIN(__lslam_msg_planar_lidar_t_get_hash(), &m->utime);
    COUNT(nr, LSLAM_MAX_BEAMS);
    TAKE(__float_decode_array, m->ranges, nr);
    COUNT(ni, LSLAM_MAX_BEAMS);
    if (ni != 0 && ni != nr) return LSLAM_LCM_MISMATCH;
    TAKE(__float_decode_array, m->intensities, ni);
    TAKE(__float_decode_array, &m->rad0, 1);
    TAKE(__float_decode_array, &m->radstep, 1);
    END();
    m->n = (uint16_t)nr;
    m->n_int = (uint16_t)ni;
    return LSLAM_LCM_OK;
}

lslam_lcm_result_t lslam_lcm_decode_features(const void *buf, size_t n, lslam_features_msg_t *m)
{
    BEGIN(__lslam_msg_features_t_get_hash(), &m->utime);
    COUNT(nf, LSLAM_LCM_MAX_FEATURES);
    TAKE(__float_decode_array, m->range, nf);
    TAKE(__float_decode_array, m->bearing, nf);
    TAKE(__float_decode_array, m->size, nf);
    END();
    m->n = (uint16_t)nf;
    return LSLAM_LCM_OK;
}

lslam_lcm_result_t lslam_lcm_decode_controls3(const void *buf, size_t n, lslam_controls3_msg_t *m)
{
    BEGIN(__lslam_msg_controls3_t_get_hash(), &m->utime);
    TAKE(__float_decode_array, m->velocity, 3);
    TAKE(__float_decode_array, m->rates, 3);
    TAKE(__int8_t_decode_array, &m->aided, 1);
    TAKE(__float_decode_array, m->rotation, 9);
    END();
    return LSLAM_LCM_OK;
}

lslam_lcm_result_t lslam_lcm_decode_features3d(const void *buf, size_t n, lslam_features3d_msg_t *m)
{
    BEGIN(__lslam_msg_features3d_t_get_hash(), &m->utime);
    COUNT(nf, LSLAM_LCM_MAX_FEATURES);
    TAKE(__float_decode_array, m->range, nf);
    TAKE(__float_decode_array, m->azimuth, nf);
    TAKE(__float_decode_array, m->elevation, nf);
    TAKE(__int32_t_decode_array, m->id, nf);
    END();
    m->n = (uint16_t)nf;
    return LSLAM_LCM_OK;
}

lslam_lcm_result_t lslam_lcm_decode_points3d(const void *buf, size_t n, lslam_points3d_msg_t *m)
{
    BEGIN(__lslam_msg_points3d_t_get_hash(), &m->utime);
    COUNT(nf, LSLAM_LCM_MAX_FEATURES);
    for (int32_t i = 0; i < nf; i++) { /* lcm's n x 3 array: row by row */
        TAKE(__float_decode_array, m->position[i], 3);
    }
    for (int32_t i = 0; i < nf; i++) {
        TAKE(__float_decode_array, m->covariance[i], 6);
    }
    TAKE(__int32_t_decode_array, m->id, nf);
    END();
    m->n = (uint16_t)nf;
    return LSLAM_LCM_OK;
}

lslam_lcm_result_t lslam_lcm_decode_map(const void *buf, size_t n, uint8_t dim, lslam_map_landmark_t *lm, uint16_t cap,
                                        uint16_t *count, int64_t *utime)
{
    if (dim != 2u && dim != 3u) return LSLAM_LCM_TYPE;
    BEGIN(__lslam_msg_map_t_get_hash(), utime);
    COUNT(nl, cap);
    for (int32_t i = 0; i < nl; i++) {
        int64_t id;
        TAKE(__int64_t_decode_array, &id, 1);
        if (id < -1 || id >= (int64_t)LSLAM_ID_UNKNOWN) return LSLAM_LCM_RANGE;
        lm[i].id = id == -1 ? LSLAM_ID_UNKNOWN : (uint32_t)id;
    }
    for (int32_t i = 0; i < nl; i++) { /* lcm's n x 3 array: row by row */
        float p[3];
        TAKE(__float_decode_array, p, 3);
        for (int c = 0; c < 3; c++) lm[i].m[c] = c < (int)dim ? p[c] : 0.0f;
    }
    for (int32_t i = 0; i < nl; i++) {
        float q[6]; /* {xx, xy, xz, yy, yz, zz} */
        TAKE(__float_decode_array, q, 6);
        if (dim == 2u) {
            const float q2[6] = {q[0], q[1], q[3], 0.0f, 0.0f, 0.0f};
            for (int c = 0; c < 6; c++) lm[i].P[c] = q2[c];
        } else {
            for (int c = 0; c < 6; c++) lm[i].P[c] = q[c];
        }
    }
    for (int32_t i = 0; i < nl; i++) {
        int8_t conf;
        TAKE(__int8_t_decode_array, &conf, 1);
        lm[i].confirmed = conf != 0 ? 1u : 0u;
    }
    for (int32_t i = 0; i < nl; i++) {
        int32_t seen;
        TAKE(__int32_t_decode_array, &seen, 1);
        if (seen < 0 || seen > (int32_t)UINT16_MAX) return LSLAM_LCM_RANGE;
        lm[i].hits = (uint16_t)seen;
    }
    END();
    *count = (uint16_t)nl;
    return LSLAM_LCM_OK;
}

/* Shepperd: the branch of the largest component, for accuracy near every rotation */
void lslam_lcm_quat_of(const float Rf[9], double q[4])
{
    double R[9];
    for (int i = 0; i < 9; i++) R[i] = (double)Rf[i];
    const double tr = R[0] + R[4] + R[8];
    if (tr > 0.0) {
        const double s = 2.0 * sqrt(1.0 + tr);
        q[0] = 0.25 * s;
        q[1] = (R[7] - R[5]) / s;
        q[2] = (R[2] - R[6]) / s;
        q[3] = (R[3] - R[1]) / s;
    } else if (R[0] > R[4] && R[0] > R[8]) {
        const double s = 2.0 * sqrt(1.0 + R[0] - R[4] - R[8]);
        q[0] = (R[7] - R[5]) / s;
        q[1] = 0.25 * s;
        q[2] = (R[1] + R[3]) / s;
        q[3] = (R[2] + R[6]) / s;
    } else if (R[4] > R[8]) {
        const double s = 2.0 * sqrt(1.0 + R[4] - R[0] - R[8]);
        q[0] = (R[2] - R[6]) / s;
        q[1] = (R[1] + R[3]) / s;
        q[2] = 0.25 * s;
        q[3] = (R[5] + R[7]) / s;
    } else {
        const double s = 2.0 * sqrt(1.0 + R[8] - R[0] - R[4]);
        q[0] = (R[3] - R[1]) / s;
        q[1] = (R[2] + R[6]) / s;
        q[2] = (R[5] + R[7]) / s;
        q[3] = 0.25 * s;
    }
    /* unit length to double precision (R is a rotation to float precision), w >= 0 */
    const double nq = (q[0] < 0.0 ? -1.0 : 1.0) / sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int i = 0; i < 4; i++) q[i] *= nq;
}
