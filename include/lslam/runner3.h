/**
 * @file runner3.h
 * @brief The runner's 6-DoF face: body velocities and rates (the controls of lslam3_control())
 *        and scans (range, azimuth, elevation, or body-frame points) pushed in any order within a
 *        latency window, fed to a 6-DoF filter in time order. The queues, the window, the
 *        duplicate checks, the counters and the events are the planar runner's (lslam/runner.h),
 *        written once for both:
 *
 *   lslam3_runner_init(&r, &f, 50000);               // 50 ms window
 *   lslam3_runner_push_control(&r, t_us, u);         // u: lslam3_control()'s six values
 *   lslam3_runner_push_scan(&r, t_us, obs, n);       // or lslam3_runner_push_points()
 *   while (lslam3_runner_next(&r, &ev) == 1) { ... }
 *   while (lslam3_runner_drain(&r, &ev) == 1) { ... }
 *
 * With window_us = 0 and samples pushed in time order each is fed at once, exactly as a direct
 * loop of lslam3_control() / lslam3_observe() calls feeds it. Fixed memory (LSLAM_RUNNER_ODOM
 * control slots, LSLAM_RUNNER_SCANS scan slots of LSLAM3_MAX_OBS observations), no allocation,
 * no clock, no I/O; the costs are the planar runner's. An event's `rep` is zero (the 6-DoF step
 * reports through its counters).
 */
#ifndef LSLAM_RUNNER3_H
#define LSLAM_RUNNER3_H

#include <stddef.h>
#include <stdint.h>

#include "lslam/config.h"
#include "lslam/filter3.h"
#include "lslam/runner.h"
#include "lslam/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** A control held by the runner (private). */
typedef struct {
    int64_t t_us;
    uint32_t seq;
    uint8_t aided; /**< 1: R is the external rotation of lslam3_control_aided() */
    float u[6];
    float R[9];
} lslam3_runner_control_t;

/** A scan held by the runner (private): spherical observations or body-frame points. */
typedef struct {
    int64_t t_us;
    uint32_t seq;
    uint16_t n;
    uint8_t points;
    union {
        lslam3_obs_t sph[LSLAM3_MAX_OBS];
        lslam3_point_t pts[LSLAM3_MAX_OBS];
    } z;
} lslam3_runner_scan_t;

/** The 6-DoF runner's state (private fields: read the counters through lslam3_runner_counters()). */
typedef struct {
    lslam_runq_t q;
    lslam3_filter_t *f;
    lslam3_runner_control_t ctl_fed; /* the last control fed (duplicate check) */
    lslam3_runner_control_t ctl[LSLAM_RUNNER_ODOM];
    lslam3_runner_scan_t scan[LSLAM_RUNNER_SCANS];
} lslam3_runner_t;

/** Attach a runner to an initialised 6-DoF filter (as lslam_runner_init(): a macro passing the
 *  caller's build key and sizeof). @return LSLAM_ERR_ARG, LSLAM_ERR_STATE, LSLAM_ERR_BUILD. */
#define lslam3_runner_init(r, f, window_us) \
    lslam3_runner_init_build((r), (f), (window_us), LSLAM_BUILD_KEY, sizeof(lslam3_runner_t))
LSLAM_NODISCARD lslam_status_t lslam3_runner_init_build(lslam3_runner_t *r, lslam3_filter_t *f, int64_t window_us,
                                                        uint32_t build_key, size_t runner_bytes);

/** A control (zero-order hold, as lslam3_control(); u copied). O(q). @return as
 *  lslam_runner_push_odometry(); LSLAM_ERR_ARG also for u == NULL. The filter checks the values
 *  when the sample is fed (the event's status). */
LSLAM_NODISCARD lslam_status_t lslam3_runner_push_control(lslam3_runner_t *r, int64_t t_us, const float u[6]);

/** A control with an external rotation (as lslam3_control_aided(); both copied). */
LSLAM_NODISCARD lslam_status_t lslam3_runner_push_control_aided(lslam3_runner_t *r, int64_t t_us, const float u[6],
                                                                const float R_given[9]);

/** A scan of n range-azimuth-elevation observations (copied; as lslam3_observe()). O(q + n).
 *  @return as lslam_runner_push_scan(), LSLAM_ERR_CAPACITY for n > LSLAM3_MAX_OBS. */
LSLAM_NODISCARD lslam_status_t lslam3_runner_push_scan(lslam3_runner_t *r, int64_t t_us, const lslam3_obs_t *obs,
                                                       uint16_t n);

/** A scan of n body-frame points (copied; as lslam3_observe_points()). */
LSLAM_NODISCARD lslam_status_t lslam3_runner_push_points(lslam3_runner_t *r, int64_t t_us, const lslam3_point_t *pts,
                                                         uint16_t n);

/** As lslam_runner_set_time(), lslam_runner_next(), lslam_runner_drain(),
 *  lslam_runner_next_due(), lslam_runner_pending(), lslam_runner_counters(). */
void lslam3_runner_set_time(lslam3_runner_t *r, int64_t now_us);
int lslam3_runner_next(lslam3_runner_t *r, lslam_runner_event_t *ev);
int lslam3_runner_drain(lslam3_runner_t *r, lslam_runner_event_t *ev);
int64_t lslam3_runner_next_due(const lslam3_runner_t *r);
uint16_t lslam3_runner_pending(const lslam3_runner_t *r);
const lslam_runner_counters_t *lslam3_runner_counters(const lslam3_runner_t *r);

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_RUNNER3_H */
