/* The particle machinery shared by every filter (internal): weights, effective sample size,
 * systematic resampling with copies that never alias, and fault handling. It knows nothing of
 * what a particle holds: resampling copies through a callback. Costs are stated per function;
 * nothing allocates. */
#ifndef LSLAM_PF_H
#define LSLAM_PF_H

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "lslam/particles.h"
#include "lslam/rng.h"
#include "lslam/types.h"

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

/* one particle's part of an observation step: observe(ctx, i, &logw[i], live) for every
 * particle; live = 0 for a faulted one (weight 0 until resampled), which only clears its record of
 * the step */
typedef void (*lslam_pf_observe_fn)(void *ctx, uint16_t i, float *logw, int live);

/* an observation step of the particle set, the one loop of every filter: each particle its own
 * parent, observe() for each, a weight that is not a number faults its particle, the weights
 * normalised (all faulted: reset, *all_faulted), systematic resampling through `copy` when the
 * effective sample size (*ess) is below ess_frac * n. Returns 1 when it resampled. Inline here so that
 * the call to lslam_pf_normalise stays an external one (the weight tests wrap it at link time).
 * O(n) + observe + copies */
static inline int lslam_pf_step(lslam_pf_t *pf, lslam_rng_t *rng, lslam_pf_observe_fn observe, lslam_pf_copy_fn copy,
                                void *ctx, float ess_frac, uint32_t *faults, int *all_faulted, float *ess)
{
    const uint16_t np = pf->n;
    for (uint16_t i = 0; i < np; i++) {
        pf->parent[i] = i;
        const int live = pf->logw[i] > -INFINITY;
        observe(ctx, i, &pf->logw[i], live);
        if (live && !(pf->logw[i] < INFINITY)) {
            /* a weight that is not a number (a likelihood of inputs at the edge of float): the
             * particle's state is not to be trusted either */
            lslam_pf_fault(&pf->logw[i], faults);
        }
    }
    *ess = lslam_pf_normalise(pf, all_faulted);
    if (*ess < ess_frac * (float)np) {
        lslam_pf_resample(pf, rng, copy, ctx);
        return 1;
    }
    return 0;
}

/* the checks every filter's scan call makes first, after f != NULL: LSLAM_ERR_ARG (obs NULL with
 * n > 0), LSLAM_ERR_STATE (not initialised), LSLAM_ERR_CAPACITY (n > max, counted in *rejected);
 * LSLAM_OK to go on. O(1) */
static inline lslam_status_t lslam_pf_scan_args(uint8_t initialised, const void *obs, uint16_t n, uint16_t max,
                                                uint32_t *rejected)
{
    if (obs == NULL && n > 0u) {
        return LSLAM_ERR_ARG;
    }
    if (initialised == 0u) {
        return LSLAM_ERR_STATE;
    }
    if (n > max) {
        (*rejected)++;
        return LSLAM_ERR_CAPACITY;
    }
    return LSLAM_OK;
}

/* what a scan step did (lslam_step_report_t), from the filter's counters after (c) and before (c0)
 * it, either dimension's (the same member names): the LSLAM_STEP_* bits of the counters that
 * grew, the matches, new landmarks and ignored observations; `extra` ORs the dimension's own bits
 * (the planar out-of-range). A macro over the two counter types: one definition for both. */
#define LSLAM_STEP_REPORT(rep, c, c0, n, resampled_, ess_, extra)                                        \
    do {                                                                                                 \
        (rep)->n_obs = (n);                                                                              \
        (rep)->resampled = (resampled_);                                                                 \
        (rep)->faults = (uint8_t)(((c)->numeric_faults != (c0)->numeric_faults ? LSLAM_STEP_NUMERIC_FAULT : 0u) | \
                                  ((c)->weight_resets != (c0)->weight_resets ? LSLAM_STEP_WEIGHT_RESET : 0u) |    \
                                  ((c)->pool_full != (c0)->pool_full ? LSLAM_STEP_POOL_FULL : 0u) |               \
                                  ((c)->dense_full != (c0)->dense_full ? LSLAM_STEP_DENSE_FULL : 0u) |            \
                                  ((c)->capped != (c0)->capped ? LSLAM_STEP_CAPPED : 0u) |                        \
                                  ((c)->psd_repairs != (c0)->psd_repairs ? LSLAM_STEP_PSD_REPAIR : 0u) |          \
                                  ((c)->time_gaps != (c0)->time_gaps ? LSLAM_STEP_TIME_GAP : 0u) | (extra));      \
        (rep)->ess = (ess_);                                                                             \
        (rep)->matched = (c)->matched - (c0)->matched;                                                   \
        (rep)->new_landmarks = (c)->new_landmarks - (c0)->new_landmarks;                                 \
        (rep)->ignored = (c)->ignored - (c0)->ignored;                                                   \
    } while (0)

/* the filter kind (0 .. n - 1) that name_of names `name`: LSLAM_OK and *out, else LSLAM_ERR_ARG
 * (none, or NULL). O(n) */
static inline lslam_status_t lslam_kind_parse(const char *name, const char *(*name_of)(unsigned), unsigned n,
                                              unsigned *out)
{
    for (unsigned i = 0; i < n && name != NULL && out != NULL; i++) {
        if (strcmp(name, name_of(i)) == 0) {
            *out = i;
            return LSLAM_OK;
        }
    }
    return LSLAM_ERR_ARG;
}

/* the largest log weight (0 when every particle has faulted). O(n) */
float lslam_pf_max_logw(const lslam_pf_t *pf);

/* index of the heaviest particle (the first of equals). O(n) */
uint16_t lslam_pf_best(const lslam_pf_t *pf);

#endif /* LSLAM_PF_H */
