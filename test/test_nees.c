/* Heading-oracle consistency (notes/algorithm.md sections 6 and 8): one particle given the true
 * heading, so that the problem is exactly linear-Gaussian; over Monte Carlo runs of the simulator
 * (planar-paper, known association) the robot-position NEES and the landmark NEES at the end of
 * the run must lie inside their two-sided 95 % chi-square bands, for lslam and lslam-exact.
 * Band: R runs give R time-averaged NEES values; their mean is compared with
 * [chi2_{2R}(0.025) / R, chi2_{2R}(0.975) / R], the band of the mean of R independent chi2(2)
 * values. Averaging over time only narrows the spread of each run's value, so this band is wide
 * enough for consistent filters (it is the standard single-step band, applied to run means). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "run.h"
#include "sim.h"

#define RUNS 40
/* chi2 quantiles with 80 degrees of freedom */
#define CHI2_80_LO 57.153
#define CHI2_80_HI 106.629

static lslam_filter_t *g_f;

static void landmark_nees(const drive_log_t *g, const lslam_filter_t *f, double *sum, size_t *n)
{
    for (uint16_t i = 0; i < lslam_landmark_count(f, 0); i++) {
        lslam_landmark_est_t e;
        lslam_landmark_get(f, 0, i, &e);
        for (size_t j = 0; j < g->n_lm; j++) {
            if (g->lm[j].id != e.id) continue;
            const double dx = e.m[0] - g->lm[j].x, dy = e.m[1] - g->lm[j].y;
            const double det = (double)e.P[0] * e.P[2] - (double)e.P[1] * e.P[1];
            *sum += (e.P[2] * dx * dx - 2.0 * e.P[1] * dx * dy + e.P[0] * dy * dy) / det;
            (*n)++;
        }
    }
}

/* Both ends of the band are checked for both filters. Plain covariance intersection at re-entry
 * (prm.ci_split = 0) measured robot 1.50 / landmark 1.24 here: conservative, below the band; the
 * split form (only the robot-correlated part of the frozen landmark is inflated) measured
 * 2.06 / 1.89 and is the default. */
static void check(lslam_filter_kind_t kind)
{
    sim_config_t c;
    char err[256];
    assert_int_equal(sim_scenario("planar-paper", NULL, NULL, &c, err, sizeof(err)), 0);
    double robot = 0.0, lmk = 0.0;
    for (int r = 0; r < RUNS; r++) {
        drive_log_t g;
        assert_int_equal(sim_run(&c, 5000u + (uint64_t)r, &g), 0);
        run_opts_t o;
        memset(&o, 0, sizeof(o));
        run_params_for_log(&g, kind, 1, &o.prm);
        o.prm.known_association = 1;
        o.seed = 1;
        o.heading_oracle = 1;
        run_result_t res;
        assert_int_equal(run_filter(&g, &o, g_f, &res), 0);
        robot += res.nees_mean;
        double s = 0.0;
        size_t n = 0;
        landmark_nees(&g, g_f, &s, &n);
        assert_true(n > 30);
        lmk += s / (double)n;
        run_result_free(&res);
        log_free(&g);
    }
    sim_config_free(&c);
    robot /= RUNS;
    lmk /= RUNS;
    printf("  %s: robot NEES %.3f, landmark NEES %.3f over %d runs; 95 %% band [%.3f, %.3f]\n",
           lslam_filter_name(kind), robot, lmk, RUNS, CHI2_80_LO / RUNS, CHI2_80_HI / RUNS);
    assert_true(robot > CHI2_80_LO / RUNS && robot < CHI2_80_HI / RUNS);
    assert_true(lmk > CHI2_80_LO / RUNS && lmk < CHI2_80_HI / RUNS);
}

static void exact_is_consistent(void **state)
{
    (void)state;
    check(LSLAM_FILTER_LSLAM_EXACT);
}

static void bounded_is_consistent(void **state)
{
    (void)state;
    check(LSLAM_FILTER_LSLAM);
}

int main(void)
{
    g_f = calloc(1, sizeof(lslam_filter_t));
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(exact_is_consistent),
        cmocka_unit_test(bounded_is_consistent),
    };
    const int rc = cmocka_run_group_tests_name("nees", tests, NULL, NULL);
    free(g_f);
    return rc;
}
