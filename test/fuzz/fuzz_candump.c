/* libFuzzer: the candump line parser on any bytes (split at newlines). Invariants: no crash or
 * sanitizer report; a line read is a frame the format holds, and written back and read again it
 * gives the same frame. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "can/candump.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *p = (const char *)data;
    size_t i = 0;
    while (i < size) {
        size_t j = i;
        while (j < size && p[j] != '\n') j++;
        int64_t t;
        char iface[16];
        lslam_can_frame_t f;
        const lslam_candump_result_t r = lslam_candump_parse(p + i, j - i, &t, iface, &f);
        if (r == LSLAM_CANDUMP_OK) {
            if (f.len > 8 || t < 0 || strlen(iface) > 15) abort();
            if (!(f.id & LSLAM_CAN_RTR_FLAG)) {
                char buf[128];
                const int n = lslam_candump_format(buf, sizeof(buf), t, iface, &f);
                int64_t t2;
                char if2[16];
                lslam_can_frame_t g;
                if (n <= 0 || lslam_candump_parse(buf, (size_t)n, &t2, if2, &g) != LSLAM_CANDUMP_OK || t2 != t ||
                    g.id != f.id || g.len != f.len || memcmp(g.data, f.data, f.len) != 0 || strcmp(if2, iface) != 0)
                    abort();
            }
        } else if (lslam_candump_str(r) == NULL) {
            abort();
        }
        i = j + 1;
    }
    return 0;
}
