/**
 * @file candump.h
 * @brief The candump log format of can-utils (`candump -l`, read by `canplayer` and `log2long`):
 *        one frame a line, `(SSSSSSSSSS.UUUUUU) IFACE ID#DATA`. A pure parser and writer: no
 *        allocation, no I/O.
 *
 * Read as can-utils reads it: the time is seconds and microseconds (the digits after the point
 * are the microseconds, as canplayer takes them); 3 hex digits of id = standard, 8 = extended
 * (the error flag 0x20000000 in it marks an error frame); `ID#` = no data, `ID#R` or `ID#Rn` = a
 * remote frame (of length n); data bytes as hex pairs, upper or lower case, optionally separated
 * by '.'; words after the frame (candump -x adds R/T) ignored. CAN FD (`ID##...`) is refused.
 */
#ifndef LSLAM_CANDUMP_H
#define LSLAM_CANDUMP_H

#include <stddef.h>
#include <stdint.h>

#include "can_odom.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    LSLAM_CANDUMP_OK = 0,
    LSLAM_CANDUMP_EMPTY = 1,       /**< a blank line (or only spaces) */
    LSLAM_CANDUMP_BAD_TIME = -1,   /**< no "(seconds.micros)" first, or micros of more than 6 digits */
    LSLAM_CANDUMP_BAD_IFACE = -2,  /**< no interface name, one longer than 15 characters, or one with a
                                        character that is not printable ASCII */
    LSLAM_CANDUMP_BAD_ID = -3,     /**< the id is not 3 or 8 hex digits, or beyond 0x7FF / 29 bits */
    LSLAM_CANDUMP_BAD_DATA = -4,   /**< odd or non-hex digits, more than 8 bytes, a bad remote length */
    LSLAM_CANDUMP_FD = -5          /**< a CAN FD frame (not read) */
} lslam_candump_result_t;

/** Parse one line (n bytes, without or with its newline). On LSLAM_CANDUMP_OK: *t_us, iface
 *  (NUL-terminated, 16 bytes) and *f. O(n). */
lslam_candump_result_t lslam_candump_parse(const char *line, size_t n, int64_t *t_us, char iface[16],
                                           lslam_can_frame_t *f);

/** A short text for a result. */
const char *lslam_candump_str(lslam_candump_result_t r);

/** Write one line as `candump -l` does (newline included) into buf; returns its length, or -1
 *  when buf is too small, t_us is negative or the frame is not one the format holds. */
int lslam_candump_format(char *buf, size_t n, int64_t t_us, const char *iface, const lslam_can_frame_t *f);

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_CANDUMP_H */
