/* libFuzzer: the map reader (src/mapio.c) on any bytes. Invariants: no crash or sanitizer report;
 * a map the check passes has every landmark readable, finite, with non-negative variances, and
 * encodes again to its own bytes but the writer's build key, capacity and so the CRC (the format
 * has one byte string per map and writer); a format-1 map encodes to a format-2 one with the same
 * landmarks, one sighting each. The first byte, when it is 2 or 3 (4 or 5: format 1), has a valid
 * header put in front (the fuzzer then reaches the records and the CRC). */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "lslam/mapio.h"

static uint8_t g_buf[LSLAM_MAP_HEADER_BYTES + LSLAM_MAP_RECORD3_BYTES * 512];
static uint8_t g_again[sizeof(g_buf)];
static lslam_map_landmark_t g_lm[512];

static void check_one(const uint8_t *b, size_t n)
{
    lslam_map_info_t info;
    lslam_map_error_t why = LSLAM_MAP_OK;
    if (lslam_map_check(b, n, &info, &why) != LSLAM_OK) {
        if (why == LSLAM_MAP_OK) abort();
        return;
    }
    if (info.dim != 2 && info.dim != 3) abort();
    if (info.count > 512) abort();
    for (uint16_t i = 0; i < info.count; i++) {
        if (lslam_map_landmark(b, n, i, &g_lm[i]) != LSLAM_OK) abort();
        for (int q = 0; q < 6; q++) {
            if (!isfinite(g_lm[i].P[q])) abort();
        }
        for (int c = 0; c < 3; c++) {
            if (!isfinite(g_lm[i].m[c])) abort();
        }
        if (g_lm[i].P[0] < 0.0f) abort();
    }
    size_t len = 0;
    if (lslam_map_encode(info.dim, g_lm, info.count, g_again, sizeof(g_again), &len) != LSLAM_OK) abort();
    if (b[4] == 1u) { /* format 1: the same landmarks in format 2, one sighting each */
        if (lslam_map_check(g_again, len, NULL, NULL) != LSLAM_OK) abort();
        for (uint16_t i = 0; i < info.count; i++) {
            lslam_map_landmark_t a;
            if (lslam_map_landmark(g_again, len, i, &a) != LSLAM_OK || g_lm[i].hits != 1u ||
                memcmp(&a, &g_lm[i], sizeof(a)) != 0)
                abort();
        }
        return;
    }
    if (len != n || memcmp(g_again, b, 8) != 0 || memcmp(g_again + 14, b + 14, 6) != 0 ||
        memcmp(g_again + LSLAM_MAP_HEADER_BYTES, b + LSLAM_MAP_HEADER_BYTES, n - LSLAM_MAP_HEADER_BYTES) != 0)
        abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    check_one(data, size);
    if (size >= 1 && data[0] >= 2 && data[0] <= 5) {
        /* a right header (and CRC) over the rest taken as records (4, 5: format 1's) */
        const uint8_t dim = (uint8_t)(data[0] & 1u ? 3u : 2u);
        const uint8_t format = data[0] >= 4 ? 1u : 2u;
        const size_t rb = (dim == 2 ? LSLAM_MAP_RECORD2_BYTES : LSLAM_MAP_RECORD3_BYTES) - (format == 1u ? 2u : 0u);
        size_t n = (size - 1) / rb;
        if (n > 64) n = 64;
        const size_t len = LSLAM_MAP_HEADER_BYTES + rb * n;
        memcpy(g_buf + LSLAM_MAP_HEADER_BYTES, data + 1, rb * n);
        const uint8_t hdr[16] = {'L', 'S', 'M', 'P', format, 0, dim, 0, 0, 0, 0, 0, 0, 0, (uint8_t)n, 0};
        memcpy(g_buf, hdr, sizeof(hdr));
        const uint32_t rbytes = (uint32_t)(rb * n);
        for (int b = 0; b < 4; b++) g_buf[16 + b] = (uint8_t)(rbytes >> (8 * b));
        memset(g_buf + 20, 0, 4);
        const uint32_t crc = lslam_crc32(g_buf, len);
        for (int b = 0; b < 4; b++) g_buf[20 + b] = (uint8_t)(crc >> (8 * b));
        check_one(g_buf, len);
    }
    return 0;
}
