/* The runner's queues, written once for the planar runner (runner.c) and the 6-DoF one
 * (runner3.c): two queues of fixed slots (odometry or controls, scans), each slot a struct that
 * starts with its int64_t time and its uint32_t push sequence; an order array per queue sorted by
 * (time, sequence) and a stack of free slots; the latency window, the record of what was fed for
 * the duplicate checks, the counters. Each face keeps its slots and makes the filter calls. */
#ifndef LSLAM_RUNQ_H
#define LSLAM_RUNQ_H

#include <stddef.h>
#include <stdint.h>

#include "lslam/runner.h"

/* a face's slots, read: the two arrays and their element sizes */
typedef struct {
    const void *odom;
    size_t odom_stride;
    const void *scan;
    size_t scan_stride;
} lslam_runq_slots_t;

/* does a held sample equal the one being pushed? */
typedef int (*lslam_runq_equal_fn)(const void *held, const void *cand);

/* the queues empty, the clock unset, the counters 0 */
void lslam_runq_reset(lslam_runq_t *q, int64_t window_us);

/* a sample at t_us older than one already fed: late (counted) */
int lslam_runq_late(lslam_runq_t *q, int64_t t_us);

/* FNV-1a over bytes (a scan part's observations, for the record of what was fed) */
uint32_t lslam_runq_hash(const void *p, size_t bytes);

/* a scan part at t_us of n observations hashing to h fed already (a duplicate: counted) */
int lslam_runq_scan_fed(lslam_runq_t *q, int64_t t_us, uint16_t n, uint32_t h);

/* room for a sample at t_us in the odometry (scan 0) or the scan queue (scan 1), whose slots
 * are `base` (elements of `stride` bytes): the slot to fill, its time and sequence set, the push
 * counted and the clock moved; -1 with *st for a duplicate of a held sample (`equal` against
 * cand) or a full queue (counted) */
int lslam_runq_insert(lslam_runq_t *q, int scan, void *base, size_t stride, int64_t t_us, lslam_runq_equal_fn equal,
                      const void *cand, lslam_status_t *st);

/* the earliest held sample if it is due (or a queue is full, or drain): 1 with its queue, slot
 * and the event's time and `forced` set; 0 when none is */
int lslam_runq_head(lslam_runq_t *q, const lslam_runq_slots_t *s, int drain, int *scan, uint8_t *slot,
                    lslam_runner_event_t *e);

/* the head fed (e->status the filter's): popped, counted, the clock of what was fed moved; a
 * scan part recorded by its size n and hash h */
void lslam_runq_fed(lslam_runq_t *q, int scan, const lslam_runner_event_t *e, uint16_t n, uint32_t h);

/* the earliest held sample's time + window_us (INT64_MAX: none) */
int64_t lslam_runq_next_due(const lslam_runq_t *q, const lslam_runq_slots_t *s);

/* the clock moved to now_us (never back) */
void lslam_runq_note_time(lslam_runq_t *q, int64_t t_us);

/* a face's init: the caller's build key and sizeof against the library's, the pointers, the
 * window, the filter initialised; then the queues reset. LSLAM_ERR_BUILD before anything else */
lslam_status_t lslam_runq_start(lslam_runq_t *q, uint32_t build_key, size_t bytes, size_t want, int have_filter,
                                int initialised, int64_t window_us);

/* feed the head (runq_head), through the face's call: it fills the event's status (and n_obs,
 * rep) and gives the scan part's size and hash; then runq_fed. 1 when a sample was fed */
typedef void (*lslam_runq_feed_fn)(void *face, int scan, uint8_t slot, lslam_runner_event_t *e, uint16_t *n, uint32_t *h);
int lslam_runq_feed(lslam_runq_t *q, const lslam_runq_slots_t *s, int drain, lslam_runner_event_t *ev,
                    lslam_runq_feed_fn fn, void *face);

/* the same bits (a duplicate is the same sample: -0 is not 0, a NaN equals itself) */
int lslam_runq_same_bits(const float *a, const float *b, size_t n);

#endif /* LSLAM_RUNQ_H */
