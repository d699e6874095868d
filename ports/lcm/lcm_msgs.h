/**
 * @file lcm_msgs.h
 * @brief Fixed-memory decoders of the LCM messages lslam reads (types in ports/lcm/types/), for
 *        the live process and replay: no allocation per message (lcm-gen's own _decode allocates
 *        its arrays), the fingerprint checked, every count bounded, the packet's length exact.
 *        Encoding (convert, the live process's outputs) uses the lcm-gen code.
 */
#ifndef LSLAM_LCM_MSGS_H
#define LSLAM_LCM_MSGS_H

#include <stddef.h>
#include <stdint.h>

#include "lslam/config.h"
#include "lslam/mapio.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Most features one features_t message may carry (more: refused). */
#define LSLAM_LCM_MAX_FEATURES 256

typedef enum {
    LSLAM_LCM_OK = 0,
    LSLAM_LCM_SHORT = -1,     /**< the packet ends inside the message */
    LSLAM_LCM_TYPE = -2,      /**< the fingerprint is not the type's */
    LSLAM_LCM_TOO_MANY = -3,  /**< a count is negative or beyond the fixed buffer */
    LSLAM_LCM_TRAILING = -4,  /**< bytes after the message */
    LSLAM_LCM_MISMATCH = -5,  /**< intensities neither 0 nor one per range */
    LSLAM_LCM_RANGE = -6      /**< a value beyond its field's range (a map's id not -1 (none) or in
                                   0 .. 2^32 - 2, its sightings not in 0 .. 65535) */
} lslam_lcm_result_t;

/** lslam.planar_lidar_t (the layout of bot_core.planar_lidar_t). */
typedef struct {
    int64_t utime;
    uint16_t n;     /**< ranges */
    uint16_t n_int; /**< intensities: 0 or n */
    float ranges[LSLAM_MAX_BEAMS];
    float intensities[LSLAM_MAX_BEAMS];
    float rad0, radstep;
} lslam_lidar_msg_t;

/** lslam.features_t. */
typedef struct {
    int64_t utime;
    uint16_t n;
    float range[LSLAM_LCM_MAX_FEATURES];
    float bearing[LSLAM_LCM_MAX_FEATURES];
    float size[LSLAM_LCM_MAX_FEATURES];
} lslam_features_msg_t;

/** lslam.controls3_t: a 6-DoF vehicle's body velocity and rates, and its rotation when aided. */
typedef struct {
    int64_t utime;
    float velocity[3];
    float rates[3];
    int8_t aided;
    float rotation[9];
} lslam_controls3_msg_t;

/** lslam.features3d_t: range, azimuth, elevation and id of each feature. */
typedef struct {
    int64_t utime;
    uint16_t n;
    float range[LSLAM_LCM_MAX_FEATURES];
    float azimuth[LSLAM_LCM_MAX_FEATURES];
    float elevation[LSLAM_LCM_MAX_FEATURES];
    int32_t id[LSLAM_LCM_MAX_FEATURES];
} lslam_features3d_msg_t;

/** lslam.points3d_t: body-frame points with their covariances and ids. */
typedef struct {
    int64_t utime;
    uint16_t n;
    float position[LSLAM_LCM_MAX_FEATURES][3];
    float covariance[LSLAM_LCM_MAX_FEATURES][6];
    int32_t id[LSLAM_LCM_MAX_FEATURES];
} lslam_points3d_msg_t;

/** Decode one packet of n bytes. O(n). */
lslam_lcm_result_t lslam_lcm_decode_lidar(const void *buf, size_t n, lslam_lidar_msg_t *m);
lslam_lcm_result_t lslam_lcm_decode_features(const void *buf, size_t n, lslam_features_msg_t *m);
lslam_lcm_result_t lslam_lcm_decode_controls3(const void *buf, size_t n, lslam_controls3_msg_t *m);
lslam_lcm_result_t lslam_lcm_decode_features3d(const void *buf, size_t n, lslam_features3d_msg_t *m);
lslam_lcm_result_t lslam_lcm_decode_points3d(const void *buf, size_t n, lslam_points3d_msg_t *m);

/** lslam.map_t into the caller's cap landmark rows (a map of dimension dim, 2 or 3: the planar
 *  rows take x, y and the covariance's xx, xy, yy; the 6-DoF rows all three and the six terms;
 *  an id -1 is LSLAM_ID_UNKNOWN), *count of them and the message's utime set; an id or a sighting
 *  count beyond its field refused (LSLAM_LCM_RANGE),
 *  more landmarks than cap LSLAM_LCM_TOO_MANY. The values are the map reader's to check
 *  (lslam_map_encode, then lslam_map_load or lslam_map_check). O(n). */
lslam_lcm_result_t lslam_lcm_decode_map(const void *buf, size_t n, uint8_t dim, lslam_map_landmark_t *lm, uint16_t cap,
                                        uint16_t *count, int64_t *utime);

const char *lslam_lcm_str(lslam_lcm_result_t r);

/** The orientation of pose_t ({w, x, y, z}, unit, w >= 0) of a rotation body to world R
 *  (row-major; a rotation to float precision). O(1). */
void lslam_lcm_quat_of(const float R[9], double q[4]);

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_LCM_MSGS_H */
