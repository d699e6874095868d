/* The global start's draws (internal), one implementation for both filters (lslam_spread,
 * lslam3_spread): a box of positions and a turn of the start's heading; where a filter keeps the
 * position as a Gaussian, each particle's covers its cell of the region (docs/maps.md). */
#ifndef LSLAM_SPREAD_H
#define LSLAM_SPREAD_H

#include <math.h>
#include <stdint.h>

#include "lslam/rng.h"
#include "mat.h"

/* 1 when every bound of the n pairs is finite and lo[i] <= hi[i] */
static inline int lslam_spread_bounds_ok(const float *lo, const float *hi, int n)
{
    for (int i = 0; i < n; i++) {
        if (!(isfinite(lo[i]) && isfinite(hi[i]) && lo[i] <= hi[i])) {
            return 0;
        }
    }
    return 1;
}

/* a draw uniform over [lo, hi] */
static inline float lslam_spread_draw(lslam_rng_t *r, float lo, float hi)
{
    return lo + (hi - lo) * lslam_rng_uniform(r);
}

/* the variance of a draw uniform over [lo, hi] */
static inline float lslam_spread_var(float lo, float hi)
{
    return (hi - lo) * (hi - lo) / 12.0f;
}

/* the side of one particle's cell, as a share of the region's, when n particles split a region
 * of d drawn dimensions (the position's and the heading) into equal cells: n^(-1/d) */
static inline float lslam_spread_cell(uint16_t n, int d)
{
    return powf((float)n, -1.0f / (float)d);
}

/* a turn of the start heading drawn uniformly over [lo, hi] [rad]; an interval of a whole turn or
 * more is the heading circle itself */
static inline float lslam_spread_turn(lslam_rng_t *r, float lo, float hi)
{
    if (hi - lo >= LSLAM_TWO_PI) {
        return LSLAM_PI * (2.0f * lslam_rng_uniform(r) - 1.0f);
    }
    return lslam_spread_draw(r, lo, hi);
}

#endif /* LSLAM_SPREAD_H */
