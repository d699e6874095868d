/* libFuzzer: the CAN odometry decoder on any sequence of frames (12 bytes each: id, length, data,
 * a time step). Invariants: no crash or sanitizer report; every frame is counted once as used or
 * refused; a sample is finite, inside the DBC's ranges and never older than the previous one. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "can/can_odom.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    lslam_can_odom_t d;
    lslam_can_odom_init(&d, 0);
    int64_t t = 0, last = INT64_MIN;
    uint32_t samples = 0, held = 0, refused = 0, foreign = 0;
    for (size_t off = 0; off + 14 <= size; off += 14) {
        lslam_can_frame_t f;
        memcpy(&f.id, data + off, 4);
        f.len = data[off + 4];
        memcpy(f.data, data + off + 5, 8);
        t += (int64_t)(int8_t)data[off + 13] * 1000; /* time may go backwards */
        lslam_can_sample_t s;
        const lslam_can_result_t r = lslam_can_odom_decode(&d, &f, t, &s);
        if (r == LSLAM_CAN_SAMPLE) {
            if (!(fabsf(s.v_mps) <= 50.0f) || !(fabsf(s.steer_rad) <= 1.2f) || s.t_us < last) abort();
            last = s.t_us;
            samples++;
        } else if (r == LSLAM_CAN_HELD) {
            held++;
        } else if (r == LSLAM_CAN_FOREIGN) {
            foreign++;
        } else {
            refused++;
        }
    }
    if (d.cnt.samples != samples || d.cnt.steering != held || d.cnt.frames != samples + held + refused + foreign)
        abort();
    const lslam_can_odom_counters_t *c = &d.cnt;
    if (c->unknown_id + c->extended != foreign) abort();
    const uint32_t reasons = c->remote + c->error_frames + c->bad_length + c->out_of_range + c->invalid +
                             c->time_backwards + c->no_steering + c->stale;
    if (reasons != refused) abort();
    return 0;
}
