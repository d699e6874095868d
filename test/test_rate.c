/* A robot reporting (v, omega): what the rate model (v, omega) is for. The simulated robot of
 * planar-diffdrive turns on the spot at every corner and reverses on two legs; its log read by the
 * rate model dead-reckons within a few metres, while the same samples forced through a car model
 * (steering = atan(omega L / v), as a user without the rate model would do) lose the heading at
 * every turn on the spot (v = 0: a car cannot turn) and end tens of metres off. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "run.h"
#include "sim.h"

static void dead_reckoning_needs_the_rate_model(void **state)
{
    (void)state;
    sim_config_t c;
    char err[256];
    assert_int_equal(sim_scenario("planar-diffdrive", NULL, NULL, &c, err, sizeof(err)), 0);
    double rate_sum = 0.0, car_sum = 0.0;
    const int runs = 5;
    for (int r = 0; r < runs; r++) {
        drive_log_t g;
        assert_int_equal(sim_run(&c, 100u + (uint64_t)r, &g), 0);
        const double e_rate = run_dead_reckoning(&g, NULL, NULL);
        /* forced through a bicycle of wheelbase 0.5 m */
        const float L = 0.5f;
        g.meta.vehicle = lslam_car_bicycle(L);
        for (size_t i = 0; i < g.n_ev; i++) {
            if (g.ev[i].kind == 'C') g.ev[i].u1 = atan2f(g.ev[i].u1 * L, g.ev[i].v_mps);
        }
        const double e_car = run_dead_reckoning(&g, NULL, NULL);
        print_message("  seed %d: dead reckoning %.2f m with the rate model, %.2f m forced through a car\n", 100 + r,
                      e_rate, e_car);
        assert_true(isfinite(e_rate) && isfinite(e_car));
        rate_sum += e_rate;
        car_sum += e_car;
        log_free(&g);
    }
    sim_config_free(&c);
    print_message("  mean over %d drives: %.2f m (rate model), %.2f m (car)\n", runs, rate_sum / runs, car_sum / runs);
    assert_true(rate_sum / runs < 4.0);
    assert_true(car_sum > 5.0 * rate_sum);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(dead_reckoning_needs_the_rate_model),
    };
    return cmocka_run_group_tests_name("rate", tests, NULL, NULL);
}
