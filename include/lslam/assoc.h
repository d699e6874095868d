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

/** Landmarks the retirement's flags cover: the larger table of the two dimensions, in bytes of bits. */
#define LSLAM_RETIRE_LM (LSLAM_MAX_LANDMARKS > LSLAM3_MAX_LANDMARKS ? LSLAM_MAX_LANDMARKS : LSLAM3_MAX_LANDMARKS)
#define LSLAM_RETIRE_BITS (((LSLAM_RETIRE_LM) + 7u) / 8u * 8u)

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

/** The joint compatibility search's scratch (src/assoc.c): the hypothesis being built - its
 *  pairs, the Cholesky factor L of their stacked innovations' covariance (lower triangle packed by
 *  rows, row i at i (i + 1) / 2) and v = L^-1 y - and the best hypothesis found. */
#define LSLAM_JOINT_ROWS (3 * LSLAM_JOINT_MAX)
typedef struct {
    float L[LSLAM_JOINT_ROWS * (LSLAM_JOINT_ROWS + 1) / 2];
    float v[LSLAM_JOINT_ROWS];
    float X[LSLAM_JOINT_ROWS * 3];        /**< L^-1 B of the pairing being tried */
    float nis[LSLAM_JOINT_MAX + 1];       /**< the joint NIS of the hypothesis' first s pairs */
    uint16_t obs[LSLAM_JOINT_MAX];        /**< the observations in the test, in search order */
    uint16_t run[LSLAM_JOINT_MAX];        /**< each one's first candidate in lslam_assoc_t.pair */
    uint8_t cnt[LSLAM_JOINT_MAX];         /**< its candidates */
    uint8_t opt[LSLAM_JOINT_MAX];         /**< the search's next option at each level */
    uint8_t paired[LSLAM_JOINT_MAX];      /**< 1: the level's option added a pairing */
    uint16_t path[LSLAM_JOINT_MAX];       /**< the hypothesis' pairings (indices into pair) */
    uint16_t best[LSLAM_JOINT_MAX];       /**< the best hypothesis: per level its pair or LSLAM_NONE */
    uint16_t level_pair[LSLAM_JOINT_MAX]; /**< per level the pairing of the path (or LSLAM_NONE) */
} lslam_joint_scratch_t;

/** Association state of one scan of one particle. */
typedef struct {
    uint8_t decision[LSLAM_MAX_OBS]; /**< what became of each observation (src/internal.h DEC_*) */
    uint8_t known[LSLAM_MAX_OBS];    /**< 1: the observation carries a known landmark id */
    uint16_t match[LSLAM_MAX_OBS];   /**< matched landmark or LSLAM_NONE */
    uint16_t mlist[LSLAM_MAX_OBS];   /**< matched observations, by decreasing likelihood */
    float min_d2[LSLAM_MAX_OBS];     /**< smallest Mahalanobis^2 over every landmark evaluated */
    uint16_t min_lm[LSLAM_MAX_OBS];  /**< the landmark of min_d2 (LSLAM_NONE: none evaluated) */
    uint32_t lmid[LSLAM_MAX_OBS];    /**< landmark id each observation was used for */
    lslam_pair_t pair[LSLAM_MAX_OBS * LSLAM_MAX_CANDIDATES]; /**< candidates, per observation by d2 */
    uint16_t order[LSLAM_MAX_OBS * LSLAM_MAX_CANDIDATES];    /**< pairs by decreasing likelihood */
    uint16_t n_pair;
    uint16_t first_, cnt_; /**< the current observation's run of candidates */
    uint16_t near_obs[LSLAM_MAX_OBS * LSLAM_MAX_CANDIDATES]; /**< retirement (both dimensions): the
                                                                  pairs of an observation and a
                                                                  confirmed landmark within
                                                                  retire_chi2 of it */
    uint16_t near_lm[LSLAM_MAX_OBS * LSLAM_MAX_CANDIDATES];
    uint16_t n_near;
    uint8_t shielded[LSLAM_RETIRE_BITS / 8u]; /**< retirement's flags per landmark within a scan (a */
    uint8_t counted[LSLAM_RETIRE_BITS / 8u];  /**< bit each, cleared for the scan's pairs first) */
    lslam_joint_scratch_t jc; /**< the joint compatibility search (when the filter runs it) */
} lslam_assoc_t;

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_ASSOC_H */
