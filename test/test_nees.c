/* Heading-oracle consistency (docs/algorithm.md, "Proving the filter"): one particle given the
 * true heading, so that the problem is linear-Gaussian up to the motion model's linearisation;
 * over Monte Carlo runs of the simulator (planar-paper, known association) the time-averaged
 * robot-position NEES and the landmark NEES at the end of the run, averaged over the runs, are
 * compared with the two-sided 95 % band of the mean of R independent chi2(2) values,
 * [chi2_{2R}(0.025) / R, chi2_{2R}(0.975) / R]. Averaging over time only narrows each run's
 * spread, so the band is wide enough for a consistent filter; with R = 400 it is 2 +- 10 % (40
 * runs gave +-33 % and could not see a 15 % covariance error).
 * The sampled heading is not part of this test: the heading-proposal draws are checked against
 * their exact posterior in test_oracle (heading_proposal_equals_kalman_filter).
 * The 6-DoF filters the same way (rotation oracle): one particle given the true rotation on the
 * 3-D simulator's 3d-loop32, known association, chi2(3), 100 runs (band 3 +- 16 %): the exact
 * variant (its first LSLAM3_MAX_ACTIVE landmarks) and the bounded one (all of them, frozen and
 * re-entered by covariance intersection). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "drive3.h"
#include "run.h"
#include "sim.h"
#include "sim3.h"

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

/* ---- 6-DoF: the rotation oracle ------------------------------------------------------------- */
#define RUNS3 100
/* chi2 quantiles with 300 degrees of freedom (Wilson-Hilferty) */
#define CHI2_3_LO 253.9
#define CHI2_3_HI 349.9

/* e^T P^-1 e for the packed 3x3 P; NAN when P is not positive definite */
static double nees3(const double e[3], const float Pf[6])
{
    const double a = Pf[0], b = Pf[1], c = Pf[2], d = Pf[3], g = Pf[4], h = Pf[5];
    const double det = a * (d * h - g * g) - b * (b * h - g * c) + c * (b * g - d * c);
    if (!(a > 0 && a * d - b * b > 0 && det > 0)) return NAN;
    const double i00 = (d * h - g * g) / det, i01 = (c * g - b * h) / det, i02 = (b * g - c * d) / det;
    const double i11 = (a * h - c * c) / det, i12 = (b * c - a * g) / det, i22 = (a * d - b * b) / det;
    return i00 * e[0] * e[0] + i11 * e[1] * e[1] + i22 * e[2] * e[2] +
           2.0 * (i01 * e[0] * e[1] + i02 * e[0] * e[2] + i12 * e[1] * e[2]);
}

static void check3(uint32_t variant, double *robot_out, double *lmk_out)
{
    lslam3_filter_t *f = calloc(1, sizeof(*f));
    assert_non_null(f);
    double robot = 0.0, lmk = 0.0;
    for (int r = 0; r < RUNS3; r++) {
        drive3_t d;
        sim3_config_t c;
        sim3_info_t in;
        char err[256];
        assert_int_equal(sim3_make("3d-loop32", 7000u + (uint64_t)r, &d, &c, &in, err, sizeof(err)), 0);
        lslam3_params_t prm;
        sim3_params(&c, &prm);
        prm.kind = variant;
        prm.n_particles = 1;
        prm.known_association = 1;
        float p0[3], R0[9];
        for (int i = 0; i < 9; i++) R0[i] = (float)d.R[0][i];
        for (int i = 0; i < 3; i++) p0[i] = (float)d.p[0][i];
        assert_int_equal(lslam3_init(f, &prm, p0, R0, 1), LSLAM_OK);
        double s = 0.0;
        size_t n = 0;
        for (size_t k = 0; k < d.n; k++) {
            float Rg[9];
            for (int i = 0; i < 9; i++) Rg[i] = (float)d.R[k][i];
            assert_int_equal(lslam3_control_aided(f, d.t_us[k], d.u[k], Rg), LSLAM_OK);
            if (d.count[k] > 0) {
                assert_int_equal(lslam3_observe(f, d.t_us[k], &d.sph[d.first[k]], d.count[k], NULL), LSLAM_OK);
            }
            if (k < 20) continue; /* the airplane's position covariance is singular until it turns */
            float p[3], P[6];
            assert_int_equal(lslam3_particle_pose(f, 0, p, P, NULL), LSLAM_OK);
            const double e[3] = {p[0] - d.p[k][0], p[1] - d.p[k][1], p[2] - d.p[k][2]};
            const double q = nees3(e, P);
            assert_false(isnan(q));
            s += q;
            n++;
        }
        robot += s / (double)n;
        s = 0.0;
        n = 0;
        for (uint16_t l = 0; l < lslam3_landmark_count(f, 0); l++) {
            float m[3], P[6];
            uint32_t id;
            assert_int_equal(lslam3_landmark_get(f, 0, l, m, P, &id), LSLAM_OK);
            const double e[3] = {m[0] - d.lm[id - 1][0], m[1] - d.lm[id - 1][1], m[2] - d.lm[id - 1][2]};
            s += nees3(e, P);
            n++;
        }
        assert_true(n >= 30);
        lmk += s / (double)n;
        drive3_free(&d);
    }
    free(f);
    *robot_out = robot / RUNS3;
    *lmk_out = lmk / RUNS3;
    printf("  3d-loop32, %s: robot NEES %.3f, landmark NEES %.3f over %d runs; 95 %% band [%.3f, %.3f]\n",
           variant == LSLAM_FILTER_LSLAM_EXACT ? "lslam-exact" : "lslam", *robot_out, *lmk_out, RUNS3, CHI2_3_LO / RUNS3,
           CHI2_3_HI / RUNS3);
}

/* given the rotations the 6-DoF position and landmarks are linear-Gaussian but for the
 * spherical measurement's first-order covariance (eq. 39) and the zero-order hold; the
 * translation at the interval's midpoint with the rotation error's term (without that term,
 * robot NEES 9.4) */
static void six_dof_is_consistent(void **state)
{
    (void)state;
    double r, l;
    check3(LSLAM_FILTER_LSLAM_EXACT, &r, &l);
    assert_true(r > CHI2_3_LO / RUNS3 && r < CHI2_3_HI / RUNS3);
    assert_true(l > CHI2_3_LO / RUNS3 && l < CHI2_3_HI / RUNS3);
    check3(LSLAM_FILTER_LSLAM, &r, &l);
    assert_true(r > CHI2_3_LO / RUNS3 && r < CHI2_3_HI / RUNS3);
    assert_true(l > CHI2_3_LO / RUNS3 && l < CHI2_3_HI / RUNS3);
}

int main(void)
{
    g_f = calloc(1, sizeof(lslam_filter_t));
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(exact_is_consistent),
        cmocka_unit_test(bounded_is_consistent),
        cmocka_unit_test(rate_model_is_consistent),
        cmocka_unit_test(six_dof_is_consistent),
    };
    const int rc = cmocka_run_group_tests_name("nees", tests, NULL, NULL);
    free(g_f);
    return rc;
}
