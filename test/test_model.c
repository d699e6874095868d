/* Models: eq. 1 rates and their derivatives (finite differences), the bicycle special case,
 * eq. 2 and its Jacobians, and the first-order covariance of eq. 18 against Monte Carlo. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "lslam/model.h"
#include "lslam/rng.h"

static void rates_match_equation_1(void **state)
{
    (void)state;
    const lslam_car_t c = lslam_car_acfr();
    const float phi = 0.7f, s = 0.2f;
    float g[2], w;
    assert_int_equal(lslam_car_rates(&c, phi, s, g, &w, NULL), LSLAM_OK);
    /* eq. 1 written out in double */
    const double T = tan(0.2), L = 2.83, H = 0.76, a = 3.78, b = 0.5, den = 1.0 - T * H / L;
    const double gx = (cos(0.7) - (a * sin(0.7) + b * cos(0.7)) * T / L) / den;
    const double gy = (sin(0.7) + (a * cos(0.7) - b * sin(0.7)) * T / L) / den;
    const double ww = T / (L - H * T);
    assert_float_equal(g[0], gx, 1e-5);
    assert_float_equal(g[1], gy, 1e-5);
    assert_float_equal(w, ww, 1e-6);
}

static void derivatives_match_finite_differences(void **state)
{
    (void)state;
    const lslam_car_t cars[2] = {lslam_car_acfr(), lslam_car_bicycle(4.0f)};
    for (int k = 0; k < 2; k++) {
        for (float phi = -3.0f; phi < 3.1f; phi += 0.9f) {
            for (float s = -0.5f; s < 0.51f; s += 0.25f) {
                float g[2], w, dg[5], gp[2], gm[2], wp, wm;
                assert_int_equal(lslam_car_rates(&cars[k], phi, s, g, &w, dg), LSLAM_OK);
                const float h = 1e-3f;
                lslam_car_rates(&cars[k], phi + h, s, gp, &wp, NULL);
                lslam_car_rates(&cars[k], phi - h, s, gm, &wm, NULL);
                assert_float_equal(dg[0], (gp[0] - gm[0]) / (2 * h), 2e-3);
                assert_float_equal(dg[1], (gp[1] - gm[1]) / (2 * h), 2e-3);
                lslam_car_rates(&cars[k], phi, s + h, gp, &wp, NULL);
                lslam_car_rates(&cars[k], phi, s - h, gm, &wm, NULL);
                assert_float_equal(dg[2], (gp[0] - gm[0]) / (2 * h), 2e-3);
                assert_float_equal(dg[3], (gp[1] - gm[1]) / (2 * h), 2e-3);
                assert_float_equal(dg[4], (wp - wm) / (2 * h), 2e-3);
            }
        }
    }
}

static void bicycle_moves_along_heading(void **state)
{
    (void)state;
    const lslam_car_t c = lslam_car_bicycle(4.0f);
    float g[2], w;
    lslam_car_rates(&c, 1.0f, 0.3f, g, &w, NULL);
    assert_float_equal(g[0], cosf(1.0f), 1e-6);
    assert_float_equal(g[1], sinf(1.0f), 1e-6);
    assert_float_equal(w, tanf(0.3f) / 4.0f, 1e-6);
}

static void steering_out_of_range_is_rejected(void **state)
{
    (void)state;
    const lslam_car_t c = lslam_car_acfr();
    float g[2], w;
    assert_int_equal(lslam_car_rates(&c, 0.0f, 1.3f, g, &w, NULL), LSLAM_ERR_NUMERIC);
    assert_int_equal(lslam_car_rates(&c, 0.0f, NAN, g, &w, NULL), LSLAM_ERR_NUMERIC);
    const lslam_car_t bad = {1.0f, 0.9f, 0.0f, 0.0f}; /* 1 - tan(s) H / L hits zero at s = 0.84 */
    assert_int_equal(lslam_car_rates(&bad, 0.0f, 0.9f, g, &w, NULL), LSLAM_ERR_NUMERIC);
    /* every output is defined on an error (no motion): a caller that goes on reads zeros */
    float dg[5];
    g[0] = g[1] = w = 7.0f;
    for (int i = 0; i < 5; i++) dg[i] = 7.0f;
    assert_int_equal(lslam_car_rates(&bad, 0.0f, 0.9f, g, &w, dg), LSLAM_ERR_NUMERIC);
    assert_true(g[0] == 0.0f && g[1] == 0.0f && w == 0.0f);
    for (int i = 0; i < 5; i++) assert_true(dg[i] == 0.0f);
}

static void range_bearing_and_jacobians(void **state)
{
    (void)state;
    const float pose[3] = {1.0f, -2.0f, 0.4f};
    float d, b, Ht[4], Hx[6];
    assert_int_equal(lslam_rb_predict(pose, 11.0f, 3.0f, &d, &b, Ht, Hx), LSLAM_OK);
    assert_float_equal(d, sqrtf(125.0f), 1e-4);
    assert_float_equal(b, atan2f(5.0f, 10.0f) - 0.4f, 1e-6);
    const float h = 1e-2f;
    float d1, b1, d2, b2;
    lslam_rb_predict(pose, 11.0f + h, 3.0f, &d1, &b1, NULL, NULL);
    lslam_rb_predict(pose, 11.0f - h, 3.0f, &d2, &b2, NULL, NULL);
    assert_float_equal(Ht[0], (d1 - d2) / (2 * h), 1e-3);
    assert_float_equal(Ht[2], (b1 - b2) / (2 * h), 1e-3);
    float p2[3] = {pose[0], pose[1], pose[2] + h};
    lslam_rb_predict(p2, 11.0f, 3.0f, &d1, &b1, NULL, NULL);
    p2[2] = pose[2] - h;
    lslam_rb_predict(p2, 11.0f, 3.0f, &d2, &b2, NULL, NULL);
    assert_float_equal(Hx[5], (b1 - b2) / (2 * h), 1e-3);
    assert_float_equal(Hx[0], -Ht[0], 1e-6);
    assert_int_equal(lslam_rb_predict(pose, 1.0f, -2.0f, &d, &b, NULL, NULL), LSLAM_ERR_SINGULAR);
}

static void cartesian_covariance_matches_monte_carlo(void **state)
{
    (void)state;
    const float d = 20.0f, b = 0.3f, phi = 1.1f, sd = 0.1f, sb = 0.0175f;
    float z[2], Q[3];
    lslam_rb_to_rel(d, b, phi, sd, sb, z, Q);
    assert_float_equal(z[0], d * cosf(phi + b), 1e-5);
    assert_float_equal(z[1], d * sinf(phi + b), 1e-5);
    lslam_rng_t r;
    lslam_rng_seed(&r, 5);
    const int n = 200000;
    double sxx = 0, sxy = 0, syy = 0;
    for (int i = 0; i < n; i++) {
        const double dd = d + sd * lslam_rng_normal(&r);
        const double bb = phi + b + sb * lslam_rng_normal(&r);
        const double x = dd * cos(bb) - z[0], y = dd * sin(bb) - z[1];
        sxx += x * x;
        sxy += x * y;
        syy += y * y;
    }
    /* first order is accurate to O(sb^2) ~ 3e-4 relative; Monte Carlo noise sqrt(2/n) = 0.3 % */
    assert_true(fabs(sxx / n - Q[0]) < 0.02 * (Q[0] + Q[2]));
    assert_true(fabs(sxy / n - Q[1]) < 0.02 * (Q[0] + Q[2]));
    assert_true(fabs(syy / n - Q[2]) < 0.02 * (Q[0] + Q[2]));
}

static void wrap_is_in_half_open_interval(void **state)
{
    (void)state;
    const float pi = 3.14159265f;
    assert_float_equal(lslam_wrap(3.0f * pi), pi, 1e-5);
    assert_float_equal(lslam_wrap(-pi), pi, 1e-5);
    assert_float_equal(lslam_wrap(0.5f), 0.5f, 0);
    for (float a = -50.0f; a < 50.0f; a += 0.37f) {
        const float w = lslam_wrap(a);
        assert_true(w > -pi - 1e-6f && w <= pi + 1e-6f);
        assert_float_equal(sinf(w), sinf(a), 1e-4);
        assert_float_equal(cosf(w), cosf(a), 1e-4);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(rates_match_equation_1),
        cmocka_unit_test(derivatives_match_finite_differences),
        cmocka_unit_test(bicycle_moves_along_heading),
        cmocka_unit_test(steering_out_of_range_is_rejected),
        cmocka_unit_test(range_bearing_and_jacobians),
        cmocka_unit_test(cartesian_covariance_matches_monte_carlo),
        cmocka_unit_test(wrap_is_in_half_open_interval),
    };
    return cmocka_run_group_tests_name("model", tests, NULL, NULL);
}
