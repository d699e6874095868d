/* What the ingest harnesses share: values taken raw from the fuzzer's bytes. */
#ifndef LSLAM_FUZZ_BYTES_H
#define LSLAM_FUZZ_BYTES_H

#include <stdint.h>
#include <string.h>

/* the next 4 bytes as a float (any bit pattern: NaN, infinities, denormals), 0 past the end */
static inline float take_f(const uint8_t **p, const uint8_t *end)
{
    float v = 0.0f;
    if (end - *p >= 4) {
        memcpy(&v, *p, 4);
        *p += 4;
    }
    return v;
}

#endif
