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
    LSLAM_ERR_BUILD = -9     /**< the caller was compiled with other capacities (config.h) than
                                  the library it links: its state structs have another layout */
} lslam_status_t;

/** Short, static, human-readable name of a status code (never NULL). */
const char *lslam_status_str(lslam_status_t s);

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

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_TYPES_H */
