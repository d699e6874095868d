/* Time handling shared by the filters (internal): the interval a motion step integrates. */
#ifndef LSLAM_CLOCK_H
#define LSLAM_CLOCK_H

#include <stdint.h>

/* seconds from the filter time t to t_us (t_us > t): an interval longer than max_gap_ms is a gap
 * in the data (a log paused, a clock jump) over which the held control is not the vehicle's, so
 * only max_gap_ms of it is integrated, and *gaps counts it */
static inline float lslam_interval_s(int64_t t, int64_t t_us, uint32_t max_gap_ms, uint32_t *gaps)
{
    int64_t span = t_us - t;
    const int64_t max_span = (int64_t)max_gap_ms * 1000;
    if (span > max_span) {
        span = max_span;
        (*gaps)++;
    }
    return (float)span * 1e-6f;
}

#endif /* LSLAM_CLOCK_H */
