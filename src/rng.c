#include "lslam/rng.h"

#include <math.h>

static uint32_t rotl32(uint32_t x, int k)
{
    return (x << k) | (x >> (32 - k));
}

static uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

void lslam_rng_seed(lslam_rng_t *r, uint64_t seed)
{
    uint64_t x = seed;
    const uint64_t a = splitmix64(&x);
    const uint64_t b = splitmix64(&x);
    r->s[0] = (uint32_t)a;
    r->s[1] = (uint32_t)(a >> 32);
    r->s[2] = (uint32_t)b;
    r->s[3] = (uint32_t)(b >> 32);
    if ((r->s[0] | r->s[1] | r->s[2] | r->s[3]) == 0u) {
        r->s[0] = 1u; /* the all-zero state is the one fixed point of xoshiro */
    }
    r->spare = 0.0f;
    r->has_spare = 0u;
}

uint32_t lslam_rng_u32(lslam_rng_t *r)
{
    uint32_t *s = r->s;
    const uint32_t result = rotl32(s[1] * 5u, 7) * 9u;
    const uint32_t t = s[1] << 9;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl32(s[3], 11);
    return result;
}

float lslam_rng_uniform(lslam_rng_t *r)
{
    return (float)(lslam_rng_u32(r) >> 8) * 0x1.0p-24f;
}

float lslam_rng_normal(lslam_rng_t *r)
{
    if (r->has_spare != 0u) {
        r->has_spare = 0u;
        return r->spare;
    }
    /* u1 in (0, 1] so that logf never sees 0 */
    const float u1 = (float)((lslam_rng_u32(r) >> 8) + 1u) * 0x1.0p-24f;
    const float u2 = lslam_rng_uniform(r);
    const float rad = sqrtf(-2.0f * logf(u1));
    const float th = 6.28318530718f * u2;
    r->spare = rad * sinf(th);
    r->has_spare = 1u;
    return rad * cosf(th);
}
