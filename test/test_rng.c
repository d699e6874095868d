/* PRNG: the known xoshiro128** sequence (reference values from an independent implementation of
 * Blackman & Vigna's code seeded by splitmix64), ranges, and the normal's moments. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "lslam/rng.h"

static void known_sequence(void **state)
{
    (void)state;
    static const uint32_t s0[6] = {0xdec9045du, 0x9a089d75u, 0xab77d362u, 0xc3e16405u, 0x5c95a8dau, 0x60dea056u};
    static const uint32_t s42[6] = {0x69e85a2au, 0xf843fad0u, 0x0105185fu, 0x8a1f1ea6u, 0xa66be2a9u, 0x9844904eu};
    lslam_rng_t r;
    lslam_rng_seed(&r, 0);
    for (int i = 0; i < 6; i++) assert_int_equal(lslam_rng_u32(&r), s0[i]);
    lslam_rng_seed(&r, 42);
    for (int i = 0; i < 6; i++) assert_int_equal(lslam_rng_u32(&r), s42[i]);
}

static void same_seed_same_stream(void **state)
{
    (void)state;
    lslam_rng_t a;
    lslam_rng_t b;
    lslam_rng_seed(&a, 7);
    lslam_rng_seed(&b, 7);
    for (int i = 0; i < 1000; i++) {
        const float x = lslam_rng_normal(&a);
        const float y = lslam_rng_normal(&b);
        assert_true(x == y);
    }
    lslam_rng_seed(&b, 8);
    int differ = 0;
    for (int i = 0; i < 10; i++) differ += lslam_rng_u32(&a) != lslam_rng_u32(&b);
    assert_true(differ >= 9);
}

static void uniform_range_and_mean(void **state)
{
    (void)state;
    lslam_rng_t r;
    lslam_rng_seed(&r, 1);
    double s = 0.0;
    const int n = 200000;
    for (int i = 0; i < n; i++) {
        const float u = lslam_rng_uniform(&r);
        assert_true(u >= 0.0f && u < 1.0f);
        s += u;
    }
    /* mean of U(0,1): 0.5 with std 0.289/sqrt(n) = 6.5e-4; 5 sigma */
    assert_true(fabs(s / n - 0.5) < 3.3e-3);
}

static void normal_moments(void **state)
{
    (void)state;
    lslam_rng_t r;
    lslam_rng_seed(&r, 3);
    const int n = 400000;
    double s1 = 0.0, s2 = 0.0, s4 = 0.0;
    for (int i = 0; i < n; i++) {
        const double x = lslam_rng_normal(&r);
        assert_true(isfinite(x));
        s1 += x;
        s2 += x * x;
        s4 += x * x * x * x;
    }
    const double m = s1 / n, v = s2 / n - m * m, k = s4 / n;
    /* 5-sigma bounds: std of the mean 1/sqrt(n) = 1.6e-3, of the variance sqrt(2/n) = 2.2e-3,
     * of the fourth moment sqrt(96/n) = 1.5e-2 (kurtosis 3) */
    assert_true(fabs(m) < 8e-3);
    assert_true(fabs(v - 1.0) < 1.2e-2);
    assert_true(fabs(k - 3.0) < 8e-2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(known_sequence),
        cmocka_unit_test(same_seed_same_stream),
        cmocka_unit_test(uniform_range_and_mean),
        cmocka_unit_test(normal_moments),
    };
    return cmocka_run_group_tests_name("rng", tests, NULL, NULL);
}
