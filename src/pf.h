/* The particle machinery shared by every filter (internal): weights, effective sample size,
 * systematic resampling with copies that never alias, and fault handling. It knows nothing of
 * what a particle holds: resampling copies through a callback. Costs are stated per function;
 * nothing allocates. */
#ifndef LSLAM_PF_H
#define LSLAM_PF_H

#include <math.h>

#include "lslam/particles.h"
#include "lslam/rng.h"

/* every particle weight 1 (log 0), each its own parent. O(n) */
void lslam_pf_reset(lslam_pf_t *pf, uint16_t n);

/* a particle whose state became non-finite: weight 0 until resampling replaces it. O(1) */
static inline void lslam_pf_fault(float *logw, uint32_t *faults)
{
    (*faults)++;
    *logw = -INFINITY;
}

/* log weights relative to the largest, the linear weights in pf->w, and the effective sample
 * size (sum w)^2 / sum w^2. When every particle has faulted the weights are reset to equal and
 * *all_faulted is set. O(n) */
float lslam_pf_normalise(lslam_pf_t *pf, int *all_faulted);

/* copy the state of particle src into particle dst (dst != src) */
typedef void (*lslam_pf_copy_fn)(void *ctx, uint16_t dst, uint16_t src);

/* systematic resampling of pf->w, in place: particles drawn k times are copied into the slots of
 * particles drawn zero times (n - 1 copies at most, each through `copy`), pf->parent records
 * where each state came from, and every log weight becomes 0. One uniform draw. O(n) + copies */
void lslam_pf_resample(lslam_pf_t *pf, lslam_rng_t *rng, lslam_pf_copy_fn copy, void *ctx);

/* the largest log weight (0 when every particle has faulted). O(n) */
float lslam_pf_max_logw(const lslam_pf_t *pf);

/* index of the heaviest particle (the first of equals). O(n) */
uint16_t lslam_pf_best(const lslam_pf_t *pf);

#endif /* LSLAM_PF_H */
