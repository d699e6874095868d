/**
 * @file particles.h
 * @brief The particle set shared by every filter of the core (planar and 3-D): log weights,
 *        the resampling bookkeeping, and the lineage of the last step.
 *
 * It lives inside a filter's state (lslam_filter_t.pf); the weights are kept apart from the
 * particles (structure of arrays) so that the machinery - normalisation, effective sample size,
 * systematic resampling, fault handling - is one implementation whatever a particle holds
 * (src/pf.c). Callers read it through the filter's accessors (lslam_best_particle,
 * lslam_particle_parent), not directly.
 */
#ifndef LSLAM_PARTICLES_H
#define LSLAM_PARTICLES_H

#include <stdint.h>

#include "lslam/config.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    float logw[LSLAM_MAX_PARTICLES];      /**< log weights, relative (the largest is 0 after a step);
                                               -INFINITY marks a particle whose state faulted */
    float w[LSLAM_MAX_PARTICLES];         /**< scratch: linear weights of the last step */
    uint16_t copies[LSLAM_MAX_PARTICLES]; /**< scratch: draws of each particle at resampling */
    uint16_t parent[LSLAM_MAX_PARTICLES]; /**< last step: particle i holds what particle parent[i]
                                               held before the resampling (i when none) */
    uint16_t n;                           /**< particles in use */
} lslam_pf_t;

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_PARTICLES_H */
