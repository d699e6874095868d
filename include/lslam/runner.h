/**
 * @file runner.h
 * @brief The one path from timestamped sensor samples to the filter: live, replay and firmware.
 *
 * Odometry and scans come from different sensors on their own schedules (CAN at 40 Hz, a laser
 * over LCM at 5 Hz, a log replayed as fast as it can be read), so they arrive out of time order.
 * The filter needs them in time order: lslam_control() and lslam_observe() refuse a sample older
 * than the filter's time. The runner holds the samples pushed in any order for a bounded
 * latency window and feeds them to the filter in time order (ties in push order):
 *
 *   lslam_runner_init(&r, &f, 50000);                    // 50 ms window
 *   lslam_runner_push_odometry(&r, t_us, v_mps, u1);     // u1: steering or yaw rate
 *   lslam_runner_push_scan(&r, t_us, obs, n);
 *   while (lslam_runner_next(&r, &ev) == 1) { ... }     // each sample now due: fed, reported
 *   ...
 *   while (lslam_runner_drain(&r, &ev) == 1) { ... }    // end of the drive: feed the rest
 *
 * A sample is due once a sample at least window_us newer has been pushed (or
 * lslam_runner_set_time() moved the clock that far). What it refuses is counted and never
 * reordered silently: a sample older than one already fed is late (dropped, `late`); an exact
 * repeat of a sample still held, of the last odometry sample fed or of one of the last four
 * scan parts fed at the latest scan time is a duplicate (dropped, `duplicates`); a full queue
 * refuses the push (LSLAM_ERR_CAPACITY, `full`; call lslam_runner_next() first - it feeds the
 * earliest sample early, counted in `forced`, whenever a queue is full). With window_us = 0
 * and samples pushed in time order each sample is fed at once, exactly as a direct loop of
 * control/observe calls would feed it.
 *
 * Fixed memory (LSLAM_RUNNER_ODOM and LSLAM_RUNNER_SCANS in config.h), no allocation, no clock,
 * no I/O. Costs: a push O(q) for q samples held (insertion by time; O(1) for samples in order)
 * plus a copy of the scan; lslam_runner_next() O(q) plus the filter call it makes.
 */
#ifndef LSLAM_RUNNER_H
#define LSLAM_RUNNER_H

#include <stddef.h>
#include <stdint.h>

#include "lslam/config.h"
#include "lslam/filter.h"
#include "lslam/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** What the runner did, summed since lslam_runner_init(). */
typedef struct {
    uint32_t odometry_in;  /**< odometry samples accepted by a push */
    uint32_t scans_in;     /**< scans accepted by a push */
    uint32_t odometry_fed; /**< odometry samples the filter accepted */
    uint32_t scans_fed;    /**< scans the filter accepted */
    uint32_t late;         /**< dropped: older than a sample already fed */
    uint32_t duplicates;   /**< dropped: the same sample (kind, time, values) held or fed already */
    uint32_t full;         /**< pushes refused: the queue of that kind was full */
    uint32_t forced;       /**< samples fed before their window was over, to make room */
    uint32_t refused;      /**< samples the filter refused (their status is in the event) */
    uint32_t bad;          /**< pushes refused: NULL pointer or more than LSLAM_MAX_OBS observations */
} lslam_runner_counters_t;

/** One sample fed to the filter by lslam_runner_next() / lslam_runner_drain(). */
typedef struct {
    uint8_t kind;           /**< LSLAM_SAMPLE_ODOMETRY or LSLAM_SAMPLE_SCAN */
    uint8_t forced;         /**< 1: fed before its window was over (a queue was full) */
    uint16_t n_obs;         /**< scans: observations */
    int64_t t_us;
    lslam_status_t status;  /**< what the filter call returned */
    lslam_step_report_t rep; /**< scans: the filter's report of the step (both dimensions) */
} lslam_runner_event_t;

#define LSLAM_SAMPLE_ODOMETRY 1u
#define LSLAM_SAMPLE_SCAN 2u

/** An odometry sample held by the runner (private). */
typedef struct {
    int64_t t_us;
    uint32_t seq;
    float v_mps, u1, phi_rad;
    uint8_t aided;
} lslam_runner_odom_t;

/** A scan held by the runner (private). */
typedef struct {
    int64_t t_us;
    uint32_t seq;
    uint16_t n;
    lslam_obs_t obs[LSLAM_MAX_OBS];
} lslam_runner_scan_t;

/** The queues' bookkeeping, the same for the planar runner and the 6-DoF one (lslam/runner3.h):
 *  the held samples' order by (time, push), the free slots, the clock, the record of what was fed
 *  for the duplicate checks, the counters (private). */
typedef struct {
    int64_t window_us;
    int64_t newest_us;  /* the latest time pushed or set */
    int64_t fed_us;     /* the time of the last sample fed */
    uint32_t seq;       /* push order, for ties */
    uint8_t n_odom, n_scan;
    uint8_t odom_order[LSLAM_RUNNER_ODOM]; /* held slots by (t, seq) */
    uint8_t scan_order[LSLAM_RUNNER_SCANS];
    uint8_t odom_free[LSLAM_RUNNER_ODOM];  /* free slots (a stack) */
    uint8_t scan_free[LSLAM_RUNNER_SCANS];
    uint8_t have_odom_fed, have_scan_fed;
    int64_t scan_fed_t_us;        /* the time of the last scan fed, and the size and hash of */
    uint8_t n_scan_fed;           /* each part fed at that time (up to 4; duplicate check) */
    uint16_t scan_fed_n[4];
    uint32_t scan_fed_hash[4];
    lslam_runner_counters_t cnt;
} lslam_runq_t;

/** The runner's state. The fields are private: read `q.cnt` through lslam_runner_counters(). */
typedef struct {
    lslam_runq_t q;
    lslam_filter_t *f;
    lslam_runner_odom_t odom_fed; /* the last odometry sample fed (duplicate check) */
    lslam_runner_odom_t odom[LSLAM_RUNNER_ODOM];
    lslam_runner_scan_t scan[LSLAM_RUNNER_SCANS];
} lslam_runner_t;

/**
 * Attach a runner to an initialised filter, with a latency window (0: feed each sample as soon
 * as nothing older can still be waited for - i.e. at once). O(capacity). A macro, as
 * lslam_init(): the caller's LSLAM_BUILD_KEY and sizeof(lslam_runner_t) are checked.
 * @return LSLAM_ERR_ARG (NULL, window_us < 0), LSLAM_ERR_STATE (filter not initialised),
 *         LSLAM_ERR_BUILD (the caller's capacities are not the library's; *r untouched).
 */
#define lslam_runner_init(r, f, window_us) \
    lslam_runner_init_build((r), (f), (window_us), LSLAM_BUILD_KEY, sizeof(lslam_runner_t))
LSLAM_NODISCARD lslam_status_t lslam_runner_init_build(lslam_runner_t *r, lslam_filter_t *f, int64_t window_us, uint32_t build_key,
                                       size_t runner_bytes);

/**
 * An odometry sample (zero-order hold, as lslam_control()). O(q).
 * @return LSLAM_OK (held); LSLAM_ERR_TIME (late: dropped and counted); LSLAM_ERR_DUPLICATE (the
 *         same sample held or fed already: dropped and counted); LSLAM_ERR_CAPACITY (queue full:
 *         call lslam_runner_next() and push again); LSLAM_ERR_ARG.
 *         Values are checked by the filter when the sample is fed (the event's status).
 */
LSLAM_NODISCARD lslam_status_t lslam_runner_push_odometry(lslam_runner_t *r, int64_t t_us, float v_mps, float u1);

/** An odometry sample with an external heading (as lslam_control_aided()). Like
 *  lslam_runner_push_odometry(). */
LSLAM_NODISCARD lslam_status_t lslam_runner_push_odometry_aided(lslam_runner_t *r, int64_t t_us, float v_mps, float u1,
                                                float phi_rad);

/**
 * A scan of n observations (copied). O(q + n).
 * @return as lslam_runner_push_odometry(); LSLAM_ERR_ARG also for obs == NULL with n > 0 and
 *         LSLAM_ERR_CAPACITY for n > LSLAM_MAX_OBS (as lslam_observe(); both counted in `bad`).
 */
LSLAM_NODISCARD lslam_status_t lslam_runner_push_scan(lslam_runner_t *r, int64_t t_us, const lslam_obs_t *obs, uint16_t n);

/** Move the runner's clock to now_us (a live process with a clock: samples older than
 *  now_us - window_us become due even when no newer sample arrives). Never moves it back. O(1). */
void lslam_runner_set_time(lslam_runner_t *r, int64_t now_us);

/**
 * Feed the earliest held sample to the filter if it is due (or a queue is full). O(q) + the
 * filter call. `ev` may be NULL.
 * @return 1 when a sample was fed (ev says what and what the filter returned), 0 when none is due.
 */
int lslam_runner_next(lslam_runner_t *r, lslam_runner_event_t *ev);

/** Feed the earliest held sample whatever the window (the end of a drive). Returns as
 *  lslam_runner_next(). */
int lslam_runner_drain(lslam_runner_t *r, lslam_runner_event_t *ev);

/** The time (on the samples' clock) at which the earliest held sample becomes due by the clock
 *  alone (its time + window_us): a live loop sleeps until then. INT64_MAX when nothing is held.
 *  O(1). */
int64_t lslam_runner_next_due(const lslam_runner_t *r);

/** Samples held, both kinds. O(1). */
uint16_t lslam_runner_pending(const lslam_runner_t *r);

/** The runner's counters. O(1). */
const lslam_runner_counters_t *lslam_runner_counters(const lslam_runner_t *r);

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_RUNNER_H */
