/**
 * @file types.h
 * @brief Status codes and small shared types of the lslam core.
 */
#ifndef LSLAM_TYPES_H
#define LSLAM_TYPES_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** A status the caller must look at: the calls that refuse input (init, control, observe, the
 *  runner's pushes) are marked so that the compiler warns where one is dropped. GCC warns even
 *  through a (void) cast: handle the status (or count it) instead. */
#if defined(__GNUC__) || defined(__clang__)
#define LSLAM_NODISCARD __attribute__((warn_unused_result))
#else
#define LSLAM_NODISCARD
#endif

/** One status enum for every call that can fail: 0 = success, negative = error. A call that
 *  returns an error has not changed the filter state (unless its contract says otherwise). */
typedef enum {
    LSLAM_OK = 0,
    LSLAM_ERR_ARG = -1,      /**< NULL pointer or argument out of its documented range */
    LSLAM_ERR_CONFIG = -2,   /**< inconsistent parameters given to lslam_init() */
    LSLAM_ERR_NUMERIC = -3,  /**< non-finite or physically impossible input value */
    LSLAM_ERR_TIME = -4,     /**< time stamp earlier than the filter's time */
    LSLAM_ERR_CAPACITY = -5, /**< more items than a compile-time capacity allows */
    LSLAM_ERR_SINGULAR = -6, /**< a matrix that must be positive definite is not */
    LSLAM_ERR_STATE = -7,    /**< filter not initialised */
    LSLAM_ERR_LIMIT = -8,    /**< a value beyond the physical limit the parameters give (speed,
                                  steering, range, bearing outside the field of view) */
    LSLAM_ERR_BUILD = -9,    /**< the caller was compiled with other capacities (config.h) than
                                  the library it links: its state structs have another layout */
    LSLAM_ERR_DUPLICATE = -10 /**< the same sample again (the runner: one held or fed already):
                                   dropped, nothing changed */
} lslam_status_t;

/** Short, static, human-readable name of a status code (never NULL). */
const char *lslam_status_str(lslam_status_t s);

/** Why lslam_params_check() or lslam3_params_check() refused a parameter set: the first
 *  parameter out of its range. */
typedef struct {
    const char *field; /**< the parameter's name as in the params struct ("vehicle.L_m"); NULL: none */
    float value;       /**< its value */
    float min, max;    /**< the allowed range; max = FLT_MAX: any finite value */
    uint8_t min_open;  /**< 1: the value must be above min (not equal) */
    uint8_t max_open;  /**< 1: the value must be below max */
    const char *note;  /**< a rule that is not only a range, or NULL */
} lslam_param_error_t;

/** The filters, one vocabulary for both dimensions, selectable at run time on one state layout:
 *  the planar filter (filter.h) builds every kind, the 6-DoF filter (filter3.h) every kind but
 *  lslam-paper. */
typedef enum {
    LSLAM_FILTER_LSLAM = 0,       /**< L-SLAM, bounded: dense KF over [p, K active] + frozen store + CI */
    LSLAM_FILTER_LSLAM_EXACT = 1, /**< L-SLAM, exact: dense KF over [p, all landmarks] (capacity K) */
    LSLAM_FILTER_LSLAM_PAPER = 2, /**< L-SLAM as in the paper: per-landmark [p; theta] KFs + smoothing */
    LSLAM_FILTER_FASTSLAM1 = 3,   /**< FastSLAM 1.0 */
    LSLAM_FILTER_FASTSLAM2 = 4    /**< FastSLAM 2.0 (pose sampled from the observation proposal) */
} lslam_filter_kind_t;

#define LSLAM_FILTER_COUNT 5

/** Name used on command lines ("lslam", "lslam-exact", "lslam-paper", "fastslam1", "fastslam2");
 *  "unknown" for a value out of range. O(1). */
const char *lslam_filter_name(lslam_filter_kind_t k);
/** Parse a name given by lslam_filter_name(). O(number of kinds).
 *  @return LSLAM_OK, LSLAM_ERR_ARG (NULL or an unknown name). */
lslam_status_t lslam_filter_parse(const char *name, lslam_filter_kind_t *out);

/** Planar pose of the tracked point (the laser) in the world frame. */
typedef struct {
    float x_m;
    float y_m;
    float phi_rad; /**< heading, wrapped to (-pi, pi] */
} lslam_pose_t;

/** Sentinel for "no index" in uint16_t index fields. */
#define LSLAM_NONE ((uint16_t)0xFFFFu)

/** Sentinel id of an observation whose landmark is unknown (the normal case). */
#define LSLAM_ID_UNKNOWN ((uint32_t)0xFFFFFFFFu)

/** One range-bearing observation of a point landmark, in the sensor frame. */
typedef struct {
    float range_m;     /**< > 0 */
    float bearing_rad; /**< relative to the vehicle heading, in [-pi, pi], counter-clockwise */
    uint32_t id;       /**< known landmark id (known-association mode) or LSLAM_ID_UNKNOWN */
} lslam_obs_t;

/** lslam_step_report_t.faults: what went wrong or was cut in this step (a bit is set when its
 *  counter of lslam_counters_t / lslam3_counters_t grew in the step; the counters keep the totals). */
enum {
    LSLAM_STEP_NUMERIC_FAULT = 1u << 0, /**< a particle's state became non-finite (numeric_faults) */
    LSLAM_STEP_WEIGHT_RESET = 1u << 1,  /**< every particle faulted: weights reset (weight_resets) */
    LSLAM_STEP_POOL_FULL = 1u << 2,     /**< a landmark not started for want of room (pool_full) */
    LSLAM_STEP_DENSE_FULL = 1u << 3,    /**< a dense slot taken from a landmark, or none free (dense_full) */
    LSLAM_STEP_CAPPED = 1u << 4,        /**< matches left out by max_updates (capped) */
    LSLAM_STEP_PSD_REPAIR = 1u << 5,    /**< a covariance repaired after rounding (psd_repairs) */
    LSLAM_STEP_TIME_GAP = 1u << 6,      /**< the interval before the scan was a gap (time_gaps) */
    LSLAM_STEP_OUT_OF_RANGE = 1u << 7   /**< observations beyond max_range_m ignored (out_of_range) */
};

/** What one scan call (lslam_observe(), lslam3_observe(), lslam3_observe_points()) did (summed
 *  over particles where it says so). */
typedef struct {
    uint16_t n_obs;
    uint8_t resampled;
    uint8_t faults; /**< LSLAM_STEP_* bits of this step */
    float ess; /**< effective sample size before resampling */
    uint32_t matched, new_landmarks, ignored; /**< summed over particles */
} lslam_step_report_t;

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_TYPES_H */
