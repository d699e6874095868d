/* Little-endian fields written and read byte by byte, and the CRC-32 register (IEEE 802.3,
 * reflected; bitwise: no table in the image): the maps' and checkpoints' framing (mapio.c,
 * checkpoint.c). Internal. */
#ifndef LSLAM_BYTES_H
#define LSLAM_BYTES_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

/* the CRC's register over n more bytes (bitwise: no table in the image) */
static inline uint32_t lslam_crc_update(uint32_t c, const uint8_t *p, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        c ^= p[i];
        for (int b = 0; b < 8; b++) {
            c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
        }
    }
    return c;
}

static inline void put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}

static inline void put_u32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) {
        p[i] = (uint8_t)(v >> (8 * i));
    }
}

static inline void put_f32(uint8_t *p, float x)
{
    uint32_t v;
    memcpy(&v, &x, sizeof(v));
    put_u32(p, v);
}

static inline uint16_t get_u16(const uint8_t *p)
{
    return (uint16_t)(p[0] | (p[1] << 8));
}

static inline uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static inline float get_f32(const uint8_t *p)
{
    const uint32_t v = get_u32(p);
    float x;
    memcpy(&x, &v, sizeof(x));
    return x;
}

/* one landmark's record at r */
#endif /* LSLAM_BYTES_H */
