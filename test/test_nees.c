/* Heading-oracle consistency (docs/algorithm.md, "Proving the filter"): one particle given the
 * true heading, so that the problem is linear-Gaussian up to the motion model's linearisation;
 * over Monte Carlo runs of the simulator (planar-paper, known association) the time-averaged
 * robot-position NEES and the landmark NEES at the end of the run, averaged over the runs, are
 * compared with the two-sided 95 % band of the mean of R independent chi2(2) values,
 * [chi2_{2R}(0.025) / R, chi2_{2R}(0.975) / R]. Averaging over time only narrows each run's
 * spread, so the band is wide enough for a consistent filter; with R = 400 it is 2 +- 10 % (40
 * runs gave +-33 % and could not see a 15 % covariance error).
 * The sampled heading is not part of this test: the heading-proposal draws are checked against
 * their exact posterior in test_oracle (heading_proposal_equals_kalman_filter). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "run.h"
#include "sim.h"

#define RUNS 400
/* chi2 quantiles with 800 degrees of freedom (Wilson-Hilferty) */
#define CHI2_LO 723.5
#define CHI2_HI 880.3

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

/* lslam-exact: both ends of the band. lslam (covariance intersection at re-entry, conservative by
 * construction): the upper end, and a lower bound of 1.43 (the band of 40 runs) against a
 * uselessly conservative filter. Measured (400 runs): lslam-exact 1.87 / 2.01, lslam 1.76 / 1.64;
 * before the translation's conditioning was relinearised (src/car.c) 2.31 / 2.40 and 2.22 / 2.04,
 * overconfident (docs/algorithm.md). Plain covariance intersection (ci_split = 0) measured robot
 * 1.50 / landmark 1.24 with 40 runs; the split form is the default. */
static void check(const char *scenario, lslam_filter_kind_t kind, int two_sided)
{
    sim_config_t c;
    char err[256];
    assert_int_equal(sim_scenario(scenario, NULL, NULL, &c, err, sizeof(err)), 0);
    double robot = 0.0, lmk = 0.0, robot2 = 0.0, lmk2 = 0.0;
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
        robot2 += res.nees_mean * res.nees_mean;
        double s = 0.0;
        size_t n = 0;
        landmark_nees(&g, g_f, &s, &n);
        assert_true(n > 30);
        lmk += s / (double)n;
        lmk2 += (s / (double)n) * (s / (double)n);
        run_result_free(&res);
        log_free(&g);
    }
    sim_config_free(&c);
    robot /= RUNS;
    lmk /= RUNS;
    const double se_r = sqrt((robot2 / RUNS - robot * robot) / (RUNS - 1));
    const double se_l = sqrt((lmk2 / RUNS - lmk * lmk) / (RUNS - 1));
    printf("  %s, %s: robot NEES %.3f (se %.3f), landmark NEES %.3f (se %.3f) over %d runs; 95 %% band [%.3f, %.3f]\n",
           scenario, lslam_filter_name(kind), robot, se_r, lmk, se_l, RUNS, CHI2_LO / RUNS, CHI2_HI / RUNS);
    const double lo = two_sided ? CHI2_LO / RUNS : 1.43;
    assert_true(robot > lo && robot < CHI2_HI / RUNS);
    assert_true(lmk > lo && lmk < CHI2_HI / RUNS);
}

static void exact_is_consistent(void **state)
{
    (void)state;
    check("planar-paper", LSLAM_FILTER_LSLAM_EXACT, 1);
}

/* the rate model (v, omega) of a robot turning on the spot and reversing (planar-diffdrive):
 * its translation given the heading is linear in the controls, so the exact filter is the exact
 * linear-Gaussian one up to the zero-order hold of the controls */
static void rate_model_is_consistent(void **state)
{
    (void)state;
    check("planar-diffdrive", LSLAM_FILTER_LSLAM_EXACT, 1);
}

static void bounded_is_consistent(void **state)
{
    (void)state;
    check("planar-paper", LSLAM_FILTER_LSLAM, 0);
}

int main(void)
{
    g_f = calloc(1, sizeof(lslam_filter_t));
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(exact_is_consistent),
        cmocka_unit_test(bounded_is_consistent),
        cmocka_unit_test(rate_model_is_consistent),
    };
    const int rc = cmocka_run_group_tests_name("nees", tests, NULL, NULL);
    free(g_f);
    return rc;
}
