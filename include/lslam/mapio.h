/**
 * @file mapio.h
 * @brief A map in bytes, for flash and disk: one particle's landmarks (planar or 6-DoF) written by
 *        the core into a caller-owned buffer and checked and read back from one - no allocation,
 *        no I/O (the port writes the bytes to a flash sector or a file).
 *
 * The format, little-endian, each field written byte by byte (no struct image; docs/maps.md):
 *
 *   header, 24 bytes: "LSMP", u16 format (2), u8 dimension (2 or 3), u8 0, u32 the writer's
 *   LSLAM_BUILD_KEY, u16 the writer's landmark capacity, u16 landmarks, u32 the records' bytes,
 *   u32 CRC-32 (IEEE 802.3) of the header with this field 0 and the records;
 *   a planar record, 27 bytes: u32 id, f32 m[2], f32 P {xx xy yy}, u8 confirmed, u16 sightings;
 *   a 6-DoF record, 42 bytes: u32 id, f32 m[3], f32 P {xx xy xz yy yz zz}, u16 sightings.
 *
 * Format 1 (the same without the sightings: 25 and 40 bytes) is read too, its sightings 1.
 *
 * A map is refused with the cause (lslam_map_error_t): cut short, another format or dimension,
 * more landmarks than this build holds, a size that is not the header's, a CRC that does not
 * match, a value not finite or a negative variance.
 */
#ifndef LSLAM_MAPIO_H
#define LSLAM_MAPIO_H

#include <stddef.h>
#include <stdint.h>

#include "lslam/filter.h"
#include "lslam/filter3.h"
#include "lslam/types.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LSLAM_MAP_FORMAT 2u
#define LSLAM_MAP_HEADER_BYTES 24u
#define LSLAM_MAP_RECORD2_BYTES 27u
#define LSLAM_MAP_RECORD3_BYTES 42u

/** Why a map was refused. */
typedef enum {
    LSLAM_MAP_OK = 0,
    LSLAM_MAP_TRUNCATED = 1, /**< shorter than its header or than the header says */
    LSLAM_MAP_MAGIC = 2,     /**< not a map (no "LSMP") */
    LSLAM_MAP_VERSION = 3,   /**< another format version */
    LSLAM_MAP_KIND = 4,      /**< a dimension neither 2 nor 3, or not the one asked for */
    LSLAM_MAP_CAPACITY = 5,  /**< more landmarks than this build holds for its dimension */
    LSLAM_MAP_SIZE = 6,      /**< the records' size not the header's count's, or bytes after them */
    LSLAM_MAP_CRC = 7,       /**< the CRC does not match: the bytes were changed */
    LSLAM_MAP_VALUE = 8      /**< a mean or covariance not finite, or a negative variance */
} lslam_map_error_t;

/** A map's header. */
typedef struct {
    uint8_t dim;        /**< 2: planar, 3: 6-DoF */
    uint16_t count;     /**< landmarks */
    uint16_t capacity;  /**< the writer's landmark capacity */
    uint32_t build_key; /**< the writer's LSLAM_BUILD_KEY */
} lslam_map_info_t;

/** One landmark of a map (planar: m[0..1], P[0..2] {xx xy yy}; 6-DoF: m[0..2], P {xx xy xz yy yz
 *  zz}). */
typedef struct {
    uint32_t id;
    float m[3];
    float P[6];
    uint8_t confirmed; /**< planar: 1 once confirmed (the 6-DoF filters keep no tentative ones: 1) */
    uint16_t hits;     /**< sightings (saturating; a filter's record keeps 255 at most; 0: a
                            surveyed landmark never seen) */
} lslam_map_landmark_t;

/** Bytes of a map of n landmarks of dimension dim (2 or 3; 0 for another). O(1). */
size_t lslam_map_bytes(uint8_t dim, uint16_t n);

/** Encode n landmarks of dimension dim into buf (cap bytes); *len the bytes written.
 *  @return LSLAM_ERR_ARG (NULL, a dimension neither 2 nor 3), LSLAM_ERR_CAPACITY (cap too small,
 *  or n beyond this build's capacity; buf untouched). O(n). */
lslam_status_t lslam_map_encode(uint8_t dim, const lslam_map_landmark_t *lm, uint16_t n, uint8_t *buf, size_t cap,
                                size_t *len);

/** The map of one particle of a planar / 6-DoF filter (every landmark, tentative ones too with
 *  confirmed 0). @return as lslam_map_encode(); LSLAM_ERR_ARG also for a bad particle or an
 *  uninitialised filter. O(L). */
lslam_status_t lslam_map_write(const lslam_filter_t *f, uint16_t particle, uint8_t *buf, size_t cap, size_t *len);
lslam_status_t lslam3_map_write(const lslam3_filter_t *f, uint16_t particle, uint8_t *buf, size_t cap, size_t *len);

/** Check a map of len bytes: every rule of the format, the CRC, every value. *info (may be NULL)
 *  its header when it passes; *why (may be NULL) the cause when not.
 *  @return LSLAM_OK, LSLAM_ERR_ARG (NULL buf), LSLAM_ERR_NUMERIC (refused: see *why). O(len). */
lslam_status_t lslam_map_check(const uint8_t *buf, size_t len, lslam_map_info_t *info, lslam_map_error_t *why);

/** Landmark i of a map that lslam_map_check() passed. @return LSLAM_ERR_ARG (NULL, i beyond the
 *  count, a map too short for it). O(1). */
lslam_status_t lslam_map_landmark(const uint8_t *buf, size_t len, uint16_t i, lslam_map_landmark_t *out);

/** Start every particle's map from a planar map (after lslam_init, before the first scan): each
 *  landmark with its mean, covariance, id and sightings, independent of the robot (the dense filters take it
 *  in exactly when it is first seen; FastSLAM's landmark filter is it); tentative ones stay
 *  tentative where the filter keeps such (promote_hits > 1), else they are confirmed. With
 *  prm.localise 1 the filter then localises on the map (no new landmarks); else it maps on from
 *  it. Under unknown association the filter's own ids continue after the map's largest.
 *  @return LSLAM_OK; LSLAM_ERR_ARG (NULL, lslam-paper: its landmarks are filters of their own
 *  with the robot); LSLAM_ERR_STATE (not initialised, or a scan or a landmark already);
 *  LSLAM_ERR_NUMERIC (the map refused, *why says why; a 6-DoF map: LSLAM_MAP_KIND);
 *  LSLAM_ERR_CAPACITY (more tentative landmarks than the list holds). Refused, the filter is
 *  unchanged. O(P L). */
lslam_status_t lslam_map_load(lslam_filter_t *f, const uint8_t *buf, size_t len, lslam_map_error_t *why);

/** The same for a 6-DoF filter and a 6-DoF map (every 6-DoF kind; prm.localise as above).
 *  @return as lslam_map_load() (a planar map: LSLAM_MAP_KIND). O(P L). */
lslam_status_t lslam3_map_load(lslam3_filter_t *f, const uint8_t *buf, size_t len, lslam_map_error_t *why);

/** A short static description of a map error. */
const char *lslam_map_error_str(lslam_map_error_t e);

/** CRC-32 (IEEE 802.3, reflected, initial and final 0xFFFFFFFF) of n bytes. O(n). */
uint32_t lslam_crc32(const uint8_t *p, size_t n);

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_MAPIO_H */
