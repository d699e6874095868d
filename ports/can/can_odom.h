/**
 * @file can_odom.h
 * @brief The vehicle's odometry from its CAN frames: wheel speed and steering angle, decoded with
 *        the code cantools generated from data/vehicle.dbc (ports/can/gen/), into samples for the
 *        runner. A pure decoder: no OS call, no allocation, no clock (time comes with the frame).
 *
 * The DBC has two frames, each from its own control unit: WHEEL_SPEED (ABS) and STEERING (EPS),
 * both with a 4-bit rolling counter and a validity bit. A steering frame updates the held
 * steering; a wheel-speed frame gives one odometry sample (its time, its speed, the held steering)
 * when the steering is fresh. The frames of the bus's other units are not ours: an id the DBC
 * does not define (`unknown_id`; with its remote requests) or an extended id (`extended`: the
 * DBC's ids are standard) is counted and passed by (LSLAM_CAN_FOREIGN: a real bus carries them,
 * they are no error). What is refused is counted and never fed:
 *   - an error frame (`error_frames`), a remote request for one of our ids (`remote`), a length
 *     other than the DBC's (`bad_length`);
 *   - a signal outside its DBC range, or not a number (`out_of_range`), a frame whose validity
 *     bit is 0 (`invalid`), a frame older than the last one (`time_backwards`);
 *   - a wheel speed with no steering yet (`no_steering`) or steering older than max_age_us
 *     (`stale`).
 * A rolling-counter jump (a frame lost on the bus) is counted in `counter_gaps`; the frame is used.
 * Cost: O(1) per frame.
 */
#ifndef LSLAM_CAN_ODOM_H
#define LSLAM_CAN_ODOM_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** A classic CAN frame. `id` carries the flags of Linux's struct can_frame can_id. */
typedef struct {
    uint32_t id;
    uint8_t len;
    uint8_t data[8];
} lslam_can_frame_t;

#define LSLAM_CAN_EFF_FLAG 0x80000000u /**< extended (29-bit) id */
#define LSLAM_CAN_RTR_FLAG 0x40000000u /**< remote transmission request */
#define LSLAM_CAN_ERR_FLAG 0x20000000u /**< error frame */
#define LSLAM_CAN_SFF_MASK 0x000007FFu
#define LSLAM_CAN_EFF_MASK 0x1FFFFFFFu

typedef struct {
    uint32_t frames;        /**< frames given to the decoder */
    uint32_t samples;       /**< odometry samples produced */
    uint32_t steering;      /**< steering frames used */
    uint32_t unknown_id;
    uint32_t extended, remote, error_frames;
    uint32_t bad_length;
    uint32_t out_of_range;
    uint32_t invalid;
    uint32_t time_backwards;
    uint32_t no_steering;
    uint32_t stale;
    uint32_t counter_gaps;
} lslam_can_odom_counters_t;

/** Decoder state (caller-owned). */
typedef struct {
    int64_t max_age_us;  /**< the steering a speed sample may use is at most this old */
    float steer_rad;     /**< the held steering */
    int64_t steer_t_us;
    int64_t last_t_us;
    uint8_t have_steer, have_t;
    uint8_t have_counter[2], counter[2]; /**< last rolling counter: [0] wheel speed, [1] steering */
    lslam_can_odom_counters_t cnt;
} lslam_can_odom_t;

/** One odometry sample. */
typedef struct {
    int64_t t_us;
    float v_mps;
    float steer_rad;
} lslam_can_sample_t;

typedef enum {
    LSLAM_CAN_FOREIGN = 2,  /**< another unit's frame (an id not in the DBC): passed by, counted */
    LSLAM_CAN_SAMPLE = 1,   /**< *out holds a new odometry sample */
    LSLAM_CAN_HELD = 0,     /**< used (a steering frame): no sample yet */
    LSLAM_CAN_REFUSED = -1  /**< not used: a counter says why */
} lslam_can_result_t;

/** Reset; max_age_us <= 0 gives the default, 4 cycles of the DBC's steering frame (100 ms). */
void lslam_can_odom_init(lslam_can_odom_t *d, int64_t max_age_us);

/** Decode one frame received at t_us. O(1). */
lslam_can_result_t lslam_can_odom_decode(lslam_can_odom_t *d, const lslam_can_frame_t *f, int64_t t_us,
                                         lslam_can_sample_t *out);

/** Encode one odometry sample as the two frames of the DBC (steering first, then the wheel speed,
 *  with the rolling counters of *counter[2], advanced): what `lslam convert` writes. Returns 0, or
 *  -1 when a value is outside its DBC range (nothing written). */
int lslam_can_odom_encode(float v_mps, float steer_rad, uint8_t counter[2], lslam_can_frame_t *steering,
                          lslam_can_frame_t *wheel_speed);

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_CAN_ODOM_H */
