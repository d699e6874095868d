/**
 * @file assoc.h
 * @brief The data-association bookkeeping shared by every filter of the core (planar and 3-D):
 *        candidate pairs per observation, the global resolution over a scan, the decisions.
 *
 * It lives in a filter's scratch space (one scan of one particle at a time); the functions are
 * internal (src/assoc.c). Callers of the library do not touch it.
 */
#ifndef LSLAM_ASSOC_H
#define LSLAM_ASSOC_H

#include <stdint.h>

#include "lslam/config.h"

#ifdef __cplusplus
extern "C" {
#endif

/** One candidate pairing of an observation with a landmark. */
typedef struct {
    float d2;  /**< Mahalanobis^2 */
    float ll;  /**< log-likelihood */
    uint16_t obs;
    uint16_t lm;
} lslam_pair_t;

/** The sampled association's draw for one particle's scan (L-SLAM, unknown association): the
 *  robot position's deviation dp ~ N(0, P_pp) at which its candidates are ranked, w = P_pp^-1 dp
 *  and Pi = P_pp^-1 (D x D row-major, D = 2 or 3); on is 1 while they are ranked at it. */
typedef struct {
    float dp[3];
    float w[3];
    float Pi[9];
    uint8_t on;
} lslam_assoc_draw_t;

/** Association state of one scan of one particle. */
typedef struct {
    uint8_t decision[LSLAM_MAX_OBS]; /**< what became of each observation (src/internal.h DEC_*) */
    uint8_t known[LSLAM_MAX_OBS];    /**< 1: the observation carries a known landmark id */
    uint16_t match[LSLAM_MAX_OBS];   /**< matched landmark or LSLAM_NONE */
    uint16_t mlist[LSLAM_MAX_OBS];   /**< matched observations, by decreasing likelihood */
    float min_d2[LSLAM_MAX_OBS];     /**< smallest Mahalanobis^2 over every landmark evaluated */
    uint32_t lmid[LSLAM_MAX_OBS];    /**< landmark id each observation was used for */
    lslam_pair_t pair[LSLAM_MAX_OBS * LSLAM_MAX_CANDIDATES]; /**< candidates, per observation by d2 */
    uint16_t order[LSLAM_MAX_OBS * LSLAM_MAX_CANDIDATES];    /**< pairs by decreasing likelihood */
    uint16_t n_pair;
    uint16_t first_, cnt_; /**< the current observation's run of candidates */
} lslam_assoc_t;

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_ASSOC_H */
