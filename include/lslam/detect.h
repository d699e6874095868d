/**
 * @file detect.h
 * @brief Point-feature detectors for planar laser scans: tree trunks and reflective beacons.
 *
 * They run onboard between the laser driver and lslam_observe(): fixed memory (a caller-owned
 * scratch struct), no allocation, no I/O, O(n) work per scan for n beams. The scan is the raw
 * word of each beam as the ACFR SICK logs store it: range in the low bits (counts of
 * range_scale_m, all ones = no return), intensity in the bits above (lslam_scan_format_t).
 *
 * The tree detector is equivalent in function to J. Guivant's detectTreesI16 (ACFR, 1999), the
 * detector behind the public Victoria Park detections; docs/detectors.md states the rules and the
 * measured agreement.
 */
#ifndef LSLAM_DETECT_H
#define LSLAM_DETECT_H

#include <stdint.h>

#include "lslam/config.h"
#include "lslam/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Layout of a raw scan. */
typedef struct {
    float first_bearing_rad; /**< bearing of beam 0 in the vehicle frame (ACFR SICK: -pi/2, the right) */
    float step_rad;          /**< angle between beams, counter-clockwise (ACFR SICK: 0.5 deg) */
    float range_scale_m;     /**< metres per range count (ACFR: 0.01) */
    uint8_t range_bits;      /**< low bits holding the range (ACFR: 13); the bits above hold intensity */
    uint16_t beams_per_pi;   /**< beams per 180 deg when step_rad = pi / beams_per_pi exactly (ACFR:
                                  360), else 0; lets the tree detector reproduce detectTreesI16's
                                  double-precision angle tests (lslam_tree_params_t.reference_rounding) */
} lslam_scan_format_t;

/** The ACFR SICK LMS layout: 361 beams over 180 deg, range in cm in 13 bits. */
lslam_scan_format_t lslam_scan_format_acfr(void);

/** One detected point feature, in the vehicle frame of lslam_obs_t. */
typedef struct {
    float range_m;     /**< to the feature's centre */
    float bearing_rad; /**< counter-clockwise from ahead */
    float size_m;      /**< trunk diameter or reflector width */
} lslam_feature_t;

/** Tree-trunk detector thresholds (lslam_tree_params_default(): detectTreesI16's values). */
typedef struct {
    float max_range_m;      /**< beams at or beyond are ignored (75) */
    float min_range_m;      /**< a trunk's first beam must be farther (1) */
    float jump_m;           /**< a range step above this starts a new segment (1.5) */
    float gap_rad;          /**< an angular gap above this starts a new segment (5 deg) */
    float occlusion_m;      /**< segments whose ends are this close are occluding each other (3) */
    uint8_t occlusion_span; /**< ... checked up to this many segments apart (3) */
    float near_angle_rad;   /**< of two segments this close in angle, the one behind is dropped (1 deg) */
    float max_size_m;       /**< first-to-last point distance of a trunk below this (1) */
    float edge_rad;         /**< a trunk must be this far inside the scan's angular range (5 pi / 306) */
    float compact_frac;     /**< |first - last range| below this share of the width (1/3) */
    uint8_t reference_rounding; /**< 1 (default): the two angle tests that fall exactly on a beam
                                     multiple (the 5 deg gap = 10 beams, the 1 deg closeness = 2
                                     beams) are decided as detectTreesI16 decides them, with its
                                     constants and its double rounding of k pi / 360 (needs
                                     fmt->beams_per_pi; ignores gap_rad and near_angle_rad); 0: the
                                     float thresholds above (a build with LSLAM_DETECT_REFERENCE 0
                                     always uses them) */
} lslam_tree_params_t;

void lslam_tree_params_default(lslam_tree_params_t *p);

/** Reflector (beacon) detector: runs of adjacent beams with a high-intensity return. */
typedef struct {
    float min_range_m;   /**< a beam counts when min < range < max (1, 30) */
    float max_range_m;
    uint8_t min_intensity; /**< intensity level (bits above the range) that counts (1) */
    uint16_t max_beams;  /**< runs longer than this are not a beacon (20) */
} lslam_reflector_params_t;

void lslam_reflector_params_default(lslam_reflector_params_t *p);

/** What one detector call saw (diagnostics; every field is a count for this scan). */
typedef struct {
    uint16_t segments;   /**< candidate segments (runs) */
    uint16_t occluded;   /**< dropped: occluded or occluding */
    uint16_t too_large;  /**< dropped: larger than max_size_m / max_beams */
    uint16_t near_edge;  /**< dropped: too close to the scan's ends, or too near */
    uint16_t not_compact; /**< dropped: not round enough */
    uint16_t found;      /**< features written */
    uint16_t dropped;    /**< features found but not written (output full) */
} lslam_detect_report_t;

/** Scratch space of the detectors (caller-owned, reused every scan; no state survives a call). */
typedef struct {
    float r[LSLAM_MAX_BEAMS];       /**< ranges of the beams in range */
    uint16_t beam[LSLAM_MAX_BEAMS]; /**< their beam indices */
    uint16_t s0[LSLAM_MAX_BEAMS];   /**< segment first point (index into r) */
    uint16_t s1[LSLAM_MAX_BEAMS];   /**< segment last point */
    uint8_t flag[LSLAM_MAX_BEAMS];  /**< segment dropped */
} lslam_detect_scratch_t;

/**
 * Tree trunks of one scan. Cost O(n). Writes at most max_out features (the rest are counted in
 * report->dropped); *n_out = features written.
 * @return LSLAM_ERR_ARG for NULL pointers, n < 2, n > LSLAM_MAX_BEAMS or a bad format/params.
 */
lslam_status_t lslam_detect_trees(const lslam_scan_format_t *fmt, const lslam_tree_params_t *prm,
                                  const uint16_t *raw, uint16_t n, lslam_detect_scratch_t *ws,
                                  lslam_feature_t *out, uint16_t max_out, uint16_t *n_out,
                                  lslam_detect_report_t *report);

/**
 * Reflectors of one scan: each run of adjacent beams whose intensity is at least min_intensity and
 * whose range is inside (min, max) gives one feature at the mean range and the mean beam angle.
 * Cost O(n). Same output contract as lslam_detect_trees().
 */
lslam_status_t lslam_detect_reflectors(const lslam_scan_format_t *fmt, const lslam_reflector_params_t *prm,
                                       const uint16_t *raw, uint16_t n, lslam_feature_t *out, uint16_t max_out,
                                       uint16_t *n_out, lslam_detect_report_t *report);

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_DETECT_H */
