/* The lineage smoother and the batch reference (tools/smooth.h): the sparse linear solve against
 * the closed form of a bridge, the exactness of the whole chain against the filter with the
 * heading given (the smoother's last node is the filter's estimate), Gauss-Newton on
 * noise-free data recovering the truth, and both smoothers beating the online estimate on a
 * simulated drive. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "common.h"
#include "smooth.h"

/* p0 (fixed) -> p1 -> p2 with odometry U0, U1 (isotropic variances q0, q1), a landmark seen from
 * p0 and p2 (isotropic r0, r2) whose sightings disagree with the odometry by e: the smoothed
 * p2 - p0 fuses the two (variances q0 + q1 and r0 + r2) and p1 takes the share q0 / (q0 + q1)
 * of the correction - the Brownian bridge */
static void linear_solve_matches_the_bridge(void **state)
{
    (void)state;
    const double U[2][2] = {{2.0, 0.0}, {2.0, 0.5}};
    const double q0 = 0.04, q1 = 0.09, r0 = 0.01, r2 = 0.02;
    const double Q[2][3] = {{q0, 0.0, q0}, {q1, 0.0, q1}};
    const double e[2] = {0.3, -0.2};
    /* landmark at m = (10, 3): z0 = m - p0, z2 = m - (p0 + U0 + U1 + e) */
    const double z0[2] = {10.0, 3.0};
    const double z2[2] = {10.0 - 4.0 - e[0], 3.0 - 0.5 - e[1]};
    const smooth_obs_t ob[2] = {{0, 77, {z0[0], z0[1]}, {r0, 0.0, r0}}, {2, 77, {z2[0], z2[1]}, {r2, 0.0, r2}}};
    const double prior[2] = {0.0, 0.0};
    double p[3][2];
    size_t nl = 0;
    assert_int_equal(smooth_solve(3, prior, 1e-12, U, Q, ob, 2, p, &nl), 0);
    assert_int_equal(nl, 1);
    const double qs = q0 + q1 + 2e-8, rs = r0 + r2 + 2e-8; /* the solver's 1e-8 floor per block */
    for (int a = 0; a < 2; a++) {
        const double odo = U[0][a] + U[1][a];
        const double lmk = z0[a] - z2[a];
        const double d = (odo / qs + lmk / rs) / (1.0 / qs + 1.0 / rs);
        assert_float_equal(p[2][a], d, 1e-6);
        const double share = (q0 + 1e-8) / qs;
        assert_float_equal(p[1][a], U[0][a] + share * (d - odo), 1e-6);
    }
    /* a singular problem is refused, not solved */
    const smooth_obs_t bad[1] = {{5, 1, {0.0, 0.0}, {r0, 0.0, r0}}};
    assert_int_equal(smooth_solve(3, prior, 1e-12, U, Q, bad, 1, p, &nl), -1);
    assert_int_equal(smooth_solve(3, prior, 0.0, U, Q, ob, 2, p, &nl), -1);
}

/* noise-free odometry and range-bearing data: from a perturbed start the batch lands on the truth */
static void batch_recovers_noise_free_truth(void **state)
{
    (void)state;
    const double truth[4][3] = {{0.0, 0.0, 0.0}, {3.0, 0.5, 0.3}, {5.0, 2.5, 1.0}, {5.5, 5.0, 1.6}};
    const double lm[3][2] = {{4.0, -3.0}, {9.0, 4.0}, {1.0, 6.0}};
    double odo[3][3], cov[3][9];
    for (int j = 0; j < 3; j++) {
        const double *a = truth[j], *b = truth[j + 1];
        const double c = cos(a[2]), s = sin(a[2]);
        odo[j][0] = c * (b[0] - a[0]) + s * (b[1] - a[1]);
        odo[j][1] = -s * (b[0] - a[0]) + c * (b[1] - a[1]);
        odo[j][2] = b[2] - a[2];
        const double C[9] = {0.04, 0.0, 0.0, 0.0, 0.04, 0.0, 0.0, 0.0, 0.001};
        memcpy(cov[j], C, sizeof(C));
    }
    batch_obs_t ob[12];
    size_t n = 0;
    for (uint32_t j = 0; j < 4; j++) {
        for (uint32_t l = 0; l < 3; l++) {
            const double dx = lm[l][0] - truth[j][0], dy = lm[l][1] - truth[j][1];
            ob[n].node = j;
            ob[n].lm = 100 + l;
            ob[n].range = hypot(dx, dy);
            ob[n].bearing = atan2(dy, dx) - truth[j][2];
            n++;
        }
    }
    double pose[4][3];
    for (int j = 0; j < 4; j++) {
        pose[j][0] = truth[j][0] + 0.3 * (j % 2 ? 1 : -1);
        pose[j][1] = truth[j][1] - 0.2 * j;
        pose[j][2] = truth[j][2] + 0.05 * j;
    }
    batch_info_t bi;
    assert_int_equal(batch_solve(4, truth[0], odo, cov, ob, n, 0.1, 0.02, 3.0, 50, pose, &bi), 0);
    assert_int_equal(bi.landmarks, 3);
    for (int j = 0; j < 4; j++) {
        for (int a = 0; a < 3; a++) assert_float_equal(pose[j][a], truth[j][a], 1e-6);
    }
    assert_true(bi.cost < 1e-10);
    assert_int_equal(batch_solve(4, truth[0], odo, cov, ob, n, 0.0, 0.02, 3.0, 50, pose, &bi), -1);
}

static drive_log_t g_log;
static lslam_filter_t *g_f;

static int setup(void **state)
{
    (void)state;
    sim_config_t c;
    char err[256];
    if (sim_scenario("planar-paper", NULL, NULL, &c, err, sizeof(err)) != 0) return -1;
    c.laps = 1;
    const int rc = sim_run(&c, 11, &g_log);
    sim_config_free(&c);
    g_f = filter_alloc();
    return rc != 0 || g_f == NULL;
}

static int teardown(void **state)
{
    (void)state;
    log_free(&g_log);
    free(g_f);
    return 0;
}

static int last_tum(const char *path, double xy[2])
{
    FILE *fp = fopen(path, "r");
    if (fp == NULL) return -1;
    char line[512];
    int ok = -1;
    while (fgets(line, sizeof(line), fp)) {
        double t;
        if (sscanf(line, "%lf %lf %lf", &t, &xy[0], &xy[1]) == 3) ok = 0;
    }
    fclose(fp);
    return ok;
}

/* smoothing on the simulated lap (seed 3): filter kind, particles, known association */
static run_opts_t smooth_opts(lslam_filter_kind_t kind, uint16_t particles, int known)
{
    run_opts_t o;
    memset(&o, 0, sizeof(o));
    run_params_for_log(&g_log, kind, particles, &o.prm);
    o.prm.known_association = known ? 1u : 0u;
    o.seed = 3;
    o.smooth = 1;
    return o;
}

/* with the true heading and the true association the translation is linear-Gaussian and the
 * filter exact: the smoother's last node must be the filter's last estimate (every particle
 * holds the same state), and the smoothed path is at least as good on average over drives */
static void smoother_ends_on_the_exact_filter(void **state)
{
    (void)state;
    char ft[] = "/tmp/lslam-smooth-XXXXXX";
    char st[] = "/tmp/lslam-smooth-XXXXXX";
    const int a = mkstemp(ft), b = mkstemp(st);
    assert_true(a >= 0 && b >= 0);
    run_opts_t o = smooth_opts(LSLAM_FILTER_LSLAM_EXACT, 4, 1);
    o.heading_oracle = 1;
    o.trajectory = fdopen(a, "w");
    o.smoothed_trajectory = fdopen(b, "w");
    run_result_t r;
    assert_int_equal(run_filter(&g_log, &o, g_f, &r), 0);
    fclose(o.trajectory);
    fclose(o.smoothed_trajectory);
    double pf[2], ps[2];
    assert_int_equal(last_tum(ft, pf), 0);
    assert_int_equal(last_tum(st, ps), 0);
    unlink(ft);
    unlink(st);
    print_message("filter end (%.5f, %.5f), smoother end (%.5f, %.5f); mean error online %.4f, smoothed %.4f\n",
                  pf[0], pf[1], ps[0], ps[1], r.pos_err_mean, r.sm_err_mean);
    /* float filter against the double smoother over a whole lap: 1 mm */
    assert_float_equal(ps[0], pf[0], 1e-3);
    assert_float_equal(ps[1], pf[1], 1e-3);
    assert_true(r.smoothed);
    assert_true(r.sm_nodes > 100 && r.sm_obs > r.sm_nodes);
    run_result_free(&r);
    /* at least as good on average: over 20 drives (one drive alone can go either way) */
    sim_config_t c;
    char err[256];
    assert_int_equal(sim_scenario("planar-paper", NULL, NULL, &c, err, sizeof(err)), 0);
    c.laps = 1;
    double on = 0, sm = 0;
    int better = 0;
    for (uint64_t seed = 20; seed < 40; seed++) {
        drive_log_t g;
        assert_int_equal(sim_run(&c, seed, &g), 0);
        run_opts_t q;
        memset(&q, 0, sizeof(q));
        run_params_for_log(&g, LSLAM_FILTER_LSLAM_EXACT, 4, &q.prm);
        q.prm.known_association = 1u;
        q.seed = 3;
        q.smooth = 1;
        q.heading_oracle = 1;
        assert_int_equal(run_filter(&g, &q, g_f, &r), 0);
        assert_true(r.smoothed);
        on += r.pos_err_mean / 20.0;
        sm += r.sm_err_mean / 20.0;
        better += r.sm_err_mean < r.pos_err_mean;
        run_result_free(&r);
        log_free(&g);
    }
    sim_config_free(&c);
    print_message("20 drives: mean error online %.4f, smoothed %.4f; smoothed better on %d\n", on, sm, better);
    assert_true(sm < on);
}

/* sampled headings (the heading proposal), known association: the smoother's model is the
 * exact filter's, so the smoothed last node is the best particle's own filtered position */
static void smoother_model_is_the_filters(void **state)
{
    (void)state;
    run_opts_t o = smooth_opts(LSLAM_FILTER_LSLAM_EXACT, 10, 1);
    run_result_t r;
    assert_int_equal(run_filter(&g_log, &o, g_f, &r), 0);
    print_message("end gap %.5f m (heading proposal)\n", r.sm_end_gap);
    assert_true(r.sm_end_gap < 1e-3);
    run_result_free(&r);
    o.prm.heading_proposal = 0; /* headings sampled in the motion model */
    assert_int_equal(run_filter(&g_log, &o, g_f, &r), 0);
    print_message("end gap %.5f m (motion-model headings)\n", r.sm_end_gap);
    assert_true(r.sm_end_gap < 1e-3);
    run_result_free(&r);
}

/* the full problem (sampled headings, unknown association) on a simulated lap: the batch
 * reference (headings re-estimated) beats the online estimate and the lineage smoother, which
 * keeps the lineage's sampled headings (docs/algorithm.md 8: it need not beat the online mean) */
static void batch_beats_the_online_estimate(void **state)
{
    (void)state;
    run_opts_t o = smooth_opts(LSLAM_FILTER_LSLAM, 10, 0);
    run_result_t r;
    assert_int_equal(run_filter(&g_log, &o, g_f, &r), 0);
    print_message("online %.3f m, lineage %.3f m, smoothed %.3f m, batch %.3f m (%d iterations)\n", r.pos_err_mean,
                  r.lin_err_mean, r.sm_err_mean, r.bt_err_mean, r.bt_iterations);
    assert_true(isfinite(r.sm_err_mean));
    /* measured 0.333 against 0.555 m (0.60). The bar was 0.5 x while the filter stored the log's
     * true landmark ids under unknown association, so the batch merged the filter's duplicate
     * landmarks by truth (0.220 m); with the filter's own ids it is 0.75 x */
    assert_true(r.bt_err_mean < 0.75 * r.pos_err_mean);
    assert_true(r.bt_err_mean < r.sm_err_mean);
    assert_true(r.bt_iterations > 1 && r.bt_iterations < SMOOTH_BATCH_ITER);
    run_result_free(&r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(linear_solve_matches_the_bridge),
        cmocka_unit_test(batch_recovers_noise_free_truth),
        cmocka_unit_test(smoother_ends_on_the_exact_filter),
        cmocka_unit_test(smoother_model_is_the_filters),
        cmocka_unit_test(batch_beats_the_online_estimate),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
