/* Inside the VM (test/vcan.sh): the SocketCAN reader on a real vcan interface. Opens IFACE with
 * the DBC's two ids as kernel filters, reads for SECONDS, and prints one line:
 *   frames N wheel N steering N other N stamped N monotonic N
 * (other: frames of ids the filter should have kept out; stamped: with the kernel's receive time;
 * monotonic: stamps never going backwards). */
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "can/gen/vehicle_can.h"
#include "linux/socketcan.h"

int main(int argc, char **argv)
{
    if (argc != 3) return 2;
    const uint32_t ids[2] = {VEHICLE_CAN_WHEEL_SPEED_FRAME_ID, VEHICLE_CAN_STEERING_FRAME_ID};
    char err[256];
    const int fd = lslam_socketcan_open(argv[1], ids, 2, err, sizeof(err));
    if (fd < 0) {
        printf("error %s\n", err);
        return 1;
    }
    lslam_socketcan_stats_t st = {0, 0, 0, 0};
    size_t wheel = 0, steer = 0, other = 0, mono = 1;
    int64_t last = 0;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    const double dur = atof(argv[2]);
    for (;;) {
        clock_gettime(CLOCK_MONOTONIC, &t1);
        if ((double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec) > dur) break;
        struct pollfd p = {fd, POLLIN, 0};
        if (poll(&p, 1, 50) <= 0) continue;
        lslam_can_frame_t f;
        int64_t t;
        while (lslam_socketcan_read(fd, &f, &t, &st) == 1) {
            if (f.id == VEHICLE_CAN_WHEEL_SPEED_FRAME_ID) wheel++;
            else if (f.id == VEHICLE_CAN_STEERING_FRAME_ID) steer++;
            else other++;
            if (t < last) mono = 0;
            last = t;
        }
    }
    printf("frames %u wheel %zu steering %zu other %zu stamped %u monotonic %zu\n", st.frames, wheel, steer, other,
           st.frames - st.no_stamp, mono);
    return 0;
}
