/**
 * @file rng.h
 * @brief Deterministic pseudo-random generator (xoshiro128**, seeded with splitmix64).
 *
 * The state lives in the caller's struct (inside the filter); the core never calls rand() or
 * reads a clock, so a run is reproduced exactly from its seed. Cost: O(1) per draw, no memory.
 */
#ifndef LSLAM_RNG_H
#define LSLAM_RNG_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    uint32_t s[4];
    float spare;    /**< second Box-Muller normal, valid when has_spare != 0 */
    uint8_t has_spare;
} lslam_rng_t;

/** Seed the generator; every seed (0 included) gives a valid non-zero state. */
void lslam_rng_seed(lslam_rng_t *r, uint64_t seed);

/** Next 32 raw bits (xoshiro128**, Blackman & Vigna 2018). */
uint32_t lslam_rng_u32(lslam_rng_t *r);

/** Uniform float in [0, 1) with 24 random bits. */
float lslam_rng_uniform(lslam_rng_t *r);

/** Standard normal (Box-Muller, pairs cached). */
float lslam_rng_normal(lslam_rng_t *r);

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_RNG_H */
