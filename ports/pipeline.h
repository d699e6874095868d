/**
 * @file pipeline.h
 * @brief The port layer's one path from decoded input to the filter, shared by `lslam live` and
 *        `lslam replay`: CAN frames through the DBC decoder, laser scans through the core's
 *        detectors, features as they are, all into the runner; the runner feeds the filter in
 *        time order. No OS call, no allocation: the platform code (SocketCAN, LCM, log readers)
 *        decodes bytes and calls these functions.
 */
#ifndef LSLAM_PIPELINE_H
#define LSLAM_PIPELINE_H

#include <stdint.h>

#include "can/can_odom.h"
#include "lcm/lcm_msgs.h"
#include "lslam/detect.h"
#include "lslam/lslam.h"
#include "lslam/runner.h"
#include "lslam/runner3.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { LSLAM_DETECTOR_TREES = 1, LSLAM_DETECTOR_REFLECTORS = 2 } lslam_detector_t;

typedef struct {
    uint32_t can_refused;    /**< CAN frames of our ids the decoder refused (its counters say why) */
    uint32_t can_foreign;    /**< CAN frames of the bus's other units (ids not in the DBC): passed by */
    uint32_t lidar_scans;    /**< laser scans through the detector */
    uint32_t feature_scans;  /**< feature messages */
    uint32_t bad_scans;      /**< scans the detector refused (size, format) */
    uint32_t obs_dropped;    /**< features beyond LSLAM_MAX_OBS in one scan */
    uint32_t push_refused;   /**< samples the runner refused (its counters say why) */
    uint32_t bad_time;       /**< scans whose time cannot be put on the arrival clock (corrupt) */
} lslam_pipeline_counters_t;

typedef struct {
    lslam_filter_t *f;
    lslam_runner_t *runner;
    lslam_can_odom_t can;
    lslam_detector_t detector;
    float range_scale_m;   /**< laser ranges -> range counts of the detectors' raw word */
    uint8_t range_bits;
    lslam_tree_params_t tree;
    lslam_reflector_params_t reflector;
    lslam_detect_scratch_t ws;
    uint16_t raw[LSLAM_MAX_BEAMS];
    lslam_feature_t feat[LSLAM_MAX_OBS];
    lslam_obs_t obs[LSLAM_MAX_OBS];
    int64_t lcm_offset_us;   /**< arrival clock - sensor clock of the laser (smallest seen) */
    uint8_t have_offset;
    lslam_pipeline_counters_t cnt;
} lslam_pipeline_t;

/** Attach to an initialised filter and runner. The laser's raw word: range counts of
 *  range_scale_m in the low range_bits bits, intensity above (the ACFR SICK: 0.01 m, 13 bits). */
void lslam_pipeline_init(lslam_pipeline_t *p, lslam_filter_t *f, lslam_runner_t *r, lslam_detector_t det,
                         float range_scale_m, uint8_t range_bits);

/** A CAN frame received at t_us: an odometry sample goes to the runner. Returns the push's status
 *  (LSLAM_OK also when the frame gave no sample). O(1). */
lslam_status_t lslam_pipeline_can(lslam_pipeline_t *p, const lslam_can_frame_t *fr, int64_t t_us);

/** A laser scan that arrived at arrival_us (the clock of the CAN frames' receive stamps): its
 *  beams as raw words through the detector, the features to the runner at the scan's time. The
 *  scan's own time (m->utime, the sensor's clock) is put on the arrival clock with the smallest
 *  arrival - utime seen so far (the clocks' offset plus the least latency), so that the two
 *  streams share one time base; where both already share it (a converted log) that is the
 *  identity. O(beams). */
lslam_status_t lslam_pipeline_lidar(lslam_pipeline_t *p, const lslam_lidar_msg_t *m, int64_t arrival_us);

/** Features already extracted, arrived at arrival_us: to the runner as a scan. O(n). */
lslam_status_t lslam_pipeline_features(lslam_pipeline_t *p, const lslam_features_msg_t *m, int64_t arrival_us);

/** The time on the arrival clock the last laser message was given (for latency figures). */
int64_t lslam_pipeline_scan_time(const lslam_pipeline_t *p, int64_t utime);

/** The raw words of a scan (what the detector reads) from its ranges and intensities: counts of
 *  range_scale_m (a range not finite, negative or beyond the field: all ones, no return). O(n). */
void lslam_pipeline_raw_words(const lslam_pipeline_t *p, const lslam_lidar_msg_t *m, uint16_t *raw);


/* ---- the 6-DoF path: controls and 3-D scans over LCM into the 6-DoF runner ------------------ */

typedef struct {
    uint32_t controls;     /**< controls3_t messages pushed */
    uint32_t bad_controls; /**< refused: aided neither 0 nor 1, or values the filter's motion model
                                has no place for (the airplane: a lateral or vertical velocity, a
                                rate about z) */
    uint32_t feature_scans; /**< features3d_t messages */
    uint32_t point_scans;   /**< points3d_t messages */
    uint32_t obs_dropped;   /**< observations beyond LSLAM3_MAX_OBS in one scan */
    uint32_t push_refused;  /**< samples the runner refused (its counters say why) */
} lslam3_pipeline_counters_t;

typedef struct {
    lslam3_runner_t *runner;
    uint32_t motion; /**< the filter's lslam3_motion_t: how the six values map to its controls */
    lslam3_obs_t sph[LSLAM3_MAX_OBS];
    lslam3_point_t pts[LSLAM3_MAX_OBS];
    lslam3_pipeline_counters_t cnt;
    int64_t offset_us; /**< arrival clock - the vehicle's clock: the smallest arrival - utime seen
                            (the clocks' offset plus the least latency); INT64_MAX: none yet */
} lslam3_pipeline_t;

/** Attach to an initialised 6-DoF runner (its filter's motion model decides the mapping). The
 *  controls and the scans carry the vehicle's one clock (utime); a receiver puts its own clock
 *  in relation to it with lslam3_pipeline_arrival (a replay need not). */
void lslam3_pipeline_init(lslam3_pipeline_t *p, lslam3_runner_t *r);

/** A control message: to the runner as lslam3_control()'s six values - the rigid body's
 *  {velocity, rates}, the airplane's {velocity[0], rates[0], rates[1]} - plain or aided.
 *  LSLAM_ERR_ARG (counted in bad_controls) for values its model has no place for. O(1). */
lslam_status_t lslam3_pipeline_controls(lslam3_pipeline_t *p, const lslam_controls3_msg_t *m);

/** A scan of range-azimuth-elevation features / of body-frame points: to the runner (ids: -1
 *  unknown; beyond LSLAM3_MAX_OBS dropped and counted). O(n). */
lslam_status_t lslam3_pipeline_features3d(lslam3_pipeline_t *p, const lslam_features3d_msg_t *m);
lslam_status_t lslam3_pipeline_points3d(lslam3_pipeline_t *p, const lslam_points3d_msg_t *m);

/** A message of the vehicle's time utime arrived at arrival_us (a receive clock: live's): the
 *  clocks' offset kept as the smallest arrival - utime seen, as the planar pipeline does for the
 *  laser, so that the runner's window is kept on the vehicle's clock. O(1). */
void lslam3_pipeline_arrival(lslam3_pipeline_t *p, int64_t utime, int64_t arrival_us);

/** The runner's clock from the arrival clock: arrival_us less the offset (nothing before the
 *  first message). O(1). */
void lslam3_pipeline_set_time(lslam3_pipeline_t *p, int64_t arrival_us);

/** When the runner's earliest held sample is due, on the arrival clock (INT64_MAX: none held, or
 *  no message yet). O(1). */
int64_t lslam3_pipeline_next_due(const lslam3_pipeline_t *p);

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_PIPELINE_H */
