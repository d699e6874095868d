/**
 * @file socketcan.h
 * @brief SocketCAN reader (Linux, CAN_RAW): kernel filters for the DBC's ids, the kernel's
 *        receive timestamps, one frame per read. The frames go to the pure decoder
 *        (can/can_odom.h) through the pipeline.
 */
#ifndef LSLAM_SOCKETCAN_H
#define LSLAM_SOCKETCAN_H

#include <stddef.h>
#include <stdint.h>

#include "can/can_odom.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    uint32_t frames;      /**< frames read */
    uint32_t short_reads; /**< records that were not one struct can_frame */
    uint32_t bad_dlc;     /**< a length above 8 */
    uint32_t no_stamp;    /**< frames without a kernel timestamp (the reader's clock used) */
} lslam_socketcan_stats_t;

/** A non-blocking CAN_RAW socket bound to ifname, receiving only the ids given (standard ids;
 *  n_ids 0: every frame), with receive timestamps. Returns the fd, or -1 with err saying why
 *  (no such interface, no CAN in this kernel, ...). */
int lslam_socketcan_open(const char *ifname, const uint32_t *ids, size_t n_ids, char *err, size_t errlen);

/** Read one frame from fd (a CAN_RAW socket, or any record-oriented fd carrying struct can_frame:
 *  tests use a socketpair). Returns 1 (a frame: *f, *t_us from the kernel's timestamp, else
 *  CLOCK_REALTIME), 0 (nothing to read now), -1 (a read error: errno says which). A record of
 *  another size or a length above 8 is counted and skipped (the call reads on). */
int lslam_socketcan_read(int fd, lslam_can_frame_t *f, int64_t *t_us, lslam_socketcan_stats_t *st);

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_SOCKETCAN_H */
