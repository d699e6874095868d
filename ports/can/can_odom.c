/* The vehicle's odometry from CAN frames (can_odom.h); the bit layout is the generated code's. */
#include "can_odom.h"

#include <string.h>

#include "gen/vehicle_can.h"

void lslam_can_odom_init(lslam_can_odom_t *d, int64_t max_age_us)
{
    memset(d, 0, sizeof(*d));
    d->max_age_us = max_age_us > 0 ? max_age_us : (int64_t)4000 * VEHICLE_CAN_STEERING_CYCLE_TIME_MS;
}

/* a rolling-counter jump on stream s */
static void check_counter(lslam_can_odom_t *d, int s, uint8_t c)
{
    if (d->have_counter[s] && c != (uint8_t)((d->counter[s] + 1u) & 0x0Fu)) {
        d->cnt.counter_gaps++;
    }
    d->counter[s] = c;
    d->have_counter[s] = 1u;
}

lslam_can_result_t lslam_can_odom_decode(lslam_can_odom_t *d, const lslam_can_frame_t *f, int64_t t_us,
                                         lslam_can_sample_t *out)
{
    d->cnt.frames++;
    if (f->id & LSLAM_CAN_ERR_FLAG) {
        d->cnt.error_frames++;
        return LSLAM_CAN_REFUSED;
    }
    if (f->id & LSLAM_CAN_EFF_FLAG) {
        d->cnt.extended++;
        return LSLAM_CAN_FOREIGN;
    }
    const uint32_t id = f->id & LSLAM_CAN_SFF_MASK;
    if (id != VEHICLE_CAN_WHEEL_SPEED_FRAME_ID && id != VEHICLE_CAN_STEERING_FRAME_ID) {
        d->cnt.unknown_id++;
        return LSLAM_CAN_FOREIGN;
    }
    if (f->id & LSLAM_CAN_RTR_FLAG) {
        d->cnt.remote++;
        return LSLAM_CAN_REFUSED;
    }
    if (f->len != 8u) { /* both frames of the DBC are 8 bytes */
        d->cnt.bad_length++;
        return LSLAM_CAN_REFUSED;
    }
    if (d->have_t && t_us < d->last_t_us) {
        d->cnt.time_backwards++;
        return LSLAM_CAN_REFUSED;
    }
    d->last_t_us = t_us;
    d->have_t = 1u;
    if (id == VEHICLE_CAN_STEERING_FRAME_ID) {
        struct vehicle_can_steering_t m;
        (void)vehicle_can_steering_unpack(&m, f->data, f->len);
        if (!vehicle_can_steering_steering_angle_is_in_range(m.steering_angle)) {
            d->cnt.out_of_range++;
            return LSLAM_CAN_REFUSED;
        }
        check_counter(d, 1, m.counter);
        if (m.valid == 0u) {
            d->cnt.invalid++;
            return LSLAM_CAN_REFUSED;
        }
        d->steer_rad = m.steering_angle;
        d->steer_t_us = t_us;
        d->have_steer = 1u;
        d->cnt.steering++;
        return LSLAM_CAN_HELD;
    }
    struct vehicle_can_wheel_speed_t m;
    (void)vehicle_can_wheel_speed_unpack(&m, f->data, f->len);
    if (!vehicle_can_wheel_speed_speed_rear_left_is_in_range(m.speed_rear_left)) {
        d->cnt.out_of_range++;
        return LSLAM_CAN_REFUSED;
    }
    check_counter(d, 0, m.counter);
    if (m.valid == 0u) {
        d->cnt.invalid++;
        return LSLAM_CAN_REFUSED;
    }
    if (!d->have_steer) {
        d->cnt.no_steering++;
        return LSLAM_CAN_REFUSED;
    }
    if (t_us - d->steer_t_us > d->max_age_us) {
        d->cnt.stale++;
        return LSLAM_CAN_REFUSED;
    }
    out->t_us = t_us;
    out->v_mps = m.speed_rear_left;
    out->steer_rad = d->steer_rad;
    d->cnt.samples++;
    return LSLAM_CAN_SAMPLE;
}

int lslam_can_odom_encode(float v_mps, float steer_rad, uint8_t counter[2], lslam_can_frame_t *steering,
                          lslam_can_frame_t *wheel_speed)
{
    if (!vehicle_can_wheel_speed_speed_rear_left_is_in_range(v_mps) ||
        !vehicle_can_steering_steering_angle_is_in_range(steer_rad)) {
        return -1;
    }
    const struct vehicle_can_steering_t st = {steer_rad, 1u, counter[1]};
    const struct vehicle_can_wheel_speed_t ws = {v_mps, counter[0], 1u};
    steering->id = VEHICLE_CAN_STEERING_FRAME_ID;
    steering->len = VEHICLE_CAN_STEERING_LENGTH;
    wheel_speed->id = VEHICLE_CAN_WHEEL_SPEED_FRAME_ID;
    wheel_speed->len = VEHICLE_CAN_WHEEL_SPEED_LENGTH;
    (void)vehicle_can_steering_pack(steering->data, &st, sizeof(steering->data));
    (void)vehicle_can_wheel_speed_pack(wheel_speed->data, &ws, sizeof(wheel_speed->data));
    counter[0] = (uint8_t)((counter[0] + 1u) & 0x0Fu);
    counter[1] = (uint8_t)((counter[1] + 1u) & 0x0Fu);
    return 0;
}
