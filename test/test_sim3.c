/* The 3-D simulator (tools/sim3.c): each scenario's geometry as the paper states it (path length,
 * features observed, the loop closing), the laser's limits, the noise it adds (unbiased, of the
 * stated standard deviation, on the controls and on each measurement), determinism per seed, and
 * the drive run through the 6-DoF filter (tools/drive3.c). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "drive3.h"
#include "eval.h"
#include "trace.h"
#include "sim3.h"

static void make(const char *name, uint64_t seed, drive3_t *d, sim3_config_t *c, sim3_info_t *in)
{
    char err[256];
    assert_int_equal(sim3_make(name, seed, d, c, in, err, sizeof(err)), 0);
}

/* the scenario's drive of seed drive_seed run with 4 particles, known association, filter seed fs */
static void known_run(const char *name, uint64_t drive_seed, uint64_t fs, drive3_t *d, lslam3_params_t *prm,
                      drive3_result_t *r)
{
    sim3_config_t c;
    sim3_info_t in;
    make(name, drive_seed, d, &c, &in);
    sim3_params(&c, prm);
    prm->n_particles = 4;
    prm->known_association = 1;
    char err[256];
    assert_int_equal(drive3_run(d, prm, fs, NULL, r, err, sizeof(err)), 0);
}

static double norm3(const double a[3], const double b[3])
{
    return sqrt(pow(a[0] - b[0], 2) + pow(a[1] - b[1], 2) + pow(a[2] - b[2], 2));
}

/* the paper's section 5.2: about 20 m and 160 features without a loop, one loop of 32 m and about
 * 190 features, one of 64 m and about 240 */
static void scenarios_have_the_papers_geometry(void **state)
{
    (void)state;
    static const struct {
        const char *name;
        double path;
        size_t lo, hi;
        int loop;
    } want[] = {{"3d-noloop", 20.0, 150, 170, 0}, {"3d-loop32", 32.0, 180, 200, 1}, {"3d-loop64", 64.0, 230, 250, 1}};
    for (size_t i = 0; i < 3; i++) {
        drive3_t d;
        sim3_config_t c;
        sim3_info_t in;
        make(want[i].name, 1, &d, &c, &in);
        print_message("  %s: %.1f m, climb %.1f m, %zu observed, %.1f in view (max %zu)\n", want[i].name, in.path_m,
                      in.climb_m, in.observed, in.in_view_mean, in.in_view_max);
        assert_true(fabs(in.path_m - want[i].path) < 0.05);
        assert_true(in.observed >= want[i].lo && in.observed <= want[i].hi);
        assert_true(in.climb_m > 2.0); /* a 3-D curve, not a planar drive */
        assert_int_equal(in.dropped, 0);
        if (want[i].loop) {
            /* it comes back within 0.2 m of where its loop began, at least 25 m of path later */
            assert_true(d.loop_step != DRIVE3_NO_LOOP && d.loop_step > d.n / 2);
            double best = INFINITY;
            for (size_t k = 0; k < 20; k++) best = fmin(best, norm3(d.p[d.loop_step], d.p[k]));
            assert_true(best < 0.2);
        } else {
            /* no revisit: every point is more than 4 m from every point more than 10 m of path back */
            assert_true(d.loop_step == DRIVE3_NO_LOOP);
            for (size_t k = 0; k < d.n; k++)
                for (size_t j = 0; j + 50 < k; j++) assert_true(norm3(d.p[k], d.p[j]) > 4.0);
        }
        drive3_free(&d);
    }
}

/* R_a^T R_b's rotation vector (log map), for the body rates of the truth */
static void log_rel(const double A[9], const double B[9], double w[3])
{
    double M[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            M[3 * i + j] = 0;
            for (int k = 0; k < 3; k++) M[3 * i + j] += A[3 * k + i] * B[3 * k + j];
        }
    const double c = fmax(-1.0, fmin(1.0, 0.5 * (M[0] + M[4] + M[8] - 1.0)));
    const double th = acos(c);
    const double s = th < 1e-9 ? 0.5 : th / (2.0 * sin(th));
    w[0] = s * (M[7] - M[5]);
    w[1] = s * (M[2] - M[6]);
    w[2] = s * (M[3] - M[1]);
}

/* only what the laser sees, with the stated noise: every observation's landmark within 4 m and
 * +-60 deg both ways of the true pose; range, azimuth and elevation residuals unbiased with the
 * stated std; the controls' residuals (speed from the truth's displacement, rates from its
 * rotation) too */
static void observations_and_controls_carry_the_stated_noise(void **state)
{
    (void)state;
    drive3_t d;
    sim3_config_t c;
    sim3_info_t in;
    make("3d-loop32", 3, &d, &c, &in);
    double s[3] = {0}, s2[3] = {0};
    size_t m = 0;
    for (size_t k = 0; k < d.n; k++) {
        for (uint16_t i = 0; i < d.count[k]; i++) {
            const lslam3_obs_t *o = &d.sph[d.first[k] + i];
            assert_true(o->id >= 1 && o->id <= d.n_lm);
            const double *t = d.lm[o->id - 1];
            double b[3];
            for (int r = 0; r < 3; r++) {
                b[r] = 0;
                for (int q = 0; q < 3; q++) b[r] += d.R[k][3 * q + r] * (t[q] - d.p[k][q]);
            }
            const double rng = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
            const double az = atan2(b[1], b[0]);
            const double el = atan2(b[2], hypot(b[0], b[1]));
            assert_true(rng <= c.range_m + 1e-9 && fabs(az) <= c.half_fov_rad + 1e-9 &&
                        fabs(el) <= c.half_fov_rad + 1e-9);
            const double e[3] = {(o->range_m - rng) / c.sigma_range_m, (o->az_rad - az) / c.sigma_az_rad,
                                 (o->el_rad - el) / c.sigma_el_rad};
            for (int r = 0; r < 3; r++) {
                s[r] += e[r];
                s2[r] += e[r] * e[r];
            }
            m++;
        }
    }
    assert_true(m > 3000);
    for (int r = 0; r < 3; r++) {
        const double mean = s[r] / (double)m;
        const double sd = sqrt(s2[r] / (double)m - mean * mean);
        print_message("  measurement %d: mean %.3f sd %.3f (in units of its sigma)\n", r, mean, sd);
        assert_true(fabs(mean) < 4.0 / sqrt((double)m) + 0.01);
        assert_true(fabs(sd - 1.0) < 0.05);
    }
    double cs[3] = {0}, cs2[3] = {0};
    const size_t n = d.n - 1;
    for (size_t k = 0; k < n; k++) {
        double w[3];
        log_rel(d.R[k], d.R[k + 1], w);
        const double e[3] = {(d.u[k][0] - norm3(d.p[k + 1], d.p[k]) / c.dt_s) / c.sigma_v_mps,
                             (d.u[k][1] - w[0] / c.dt_s) / c.sigma_w_rps, (d.u[k][2] - w[1] / c.dt_s) / c.sigma_w_rps};
        assert_true(fabs(w[2]) < 1e-3); /* the airplane never yaws in its own frame */
        for (int r = 0; r < 3; r++) {
            cs[r] += e[r];
            cs2[r] += e[r] * e[r];
        }
    }
    for (int r = 0; r < 3; r++) {
        const double mean = cs[r] / (double)n;
        const double sd = sqrt(cs2[r] / (double)n - mean * mean);
        print_message("  control %d: mean %.3f sd %.3f (in units of its sigma)\n", r, mean, sd);
        assert_true(fabs(mean) < 0.25);
        assert_true(fabs(sd - 1.0) < 0.15);
    }
    drive3_free(&d);
}

/* the map and the truth belong to the scenario, the noise to the seed */
static void seed_draws_only_the_noise(void **state)
{
    (void)state;
    drive3_t a, b, a2;
    sim3_config_t c;
    sim3_info_t in;
    make("3d-noloop", 1, &a, &c, &in);
    make("3d-noloop", 2, &b, &c, &in);
    make("3d-noloop", 1, &a2, &c, &in);
    assert_int_equal(a.n, b.n);
    assert_int_equal(a.n_lm, b.n_lm);
    assert_memory_equal(a.p, b.p, a.n * sizeof(*a.p));
    assert_memory_equal(a.R, b.R, a.n * sizeof(*a.R));
    assert_memory_equal(a.lm, b.lm, a.n_lm * sizeof(*a.lm));
    assert_memory_not_equal(a.u, b.u, a.n * sizeof(*a.u));
    assert_memory_equal(a.u, a2.u, a.n * sizeof(*a.u));
    assert_int_equal(a.n_obs, a2.n_obs);
    assert_memory_equal(a.sph, a2.sph, a.n_obs * sizeof(*a.sph));
    drive3_free(&a);
    drive3_free(&b);
    drive3_free(&a2);
    char err[256];
    drive3_t d;
    assert_int_equal(sim3_make("3d-loop99", 1, &d, &c, &in, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "3d-loop99"));
    assert_false(sim3_is("planar-paper"));
    assert_true(sim3_is("3d-loop64"));
}

/* drive3_run: every step scored against the truth (the estimate and dead reckoning), the loop's
 * closure at loop_step, a scan counted per step with observations; a filter whose motion model
 * is not the drive's refused */
static void run_scores_against_the_truth(void **state)
{
    (void)state;
    drive3_t d;
    lslam3_params_t prm;
    drive3_result_t r;
    char err[256];
    known_run("3d-loop32", 1, 1, &d, &prm, &r);
    assert_int_equal(r.steps, d.n);
    assert_int_equal(r.scans, d.n - 1);
    assert_false(isnan(r.loop_closure_error_m));
    assert_true(r.pos_err_mean < 0.5 && r.dr_pos_err_mean > 0.0);
    prm.motion = LSLAM3_MOTION_RIGID;
    assert_int_equal(drive3_run(&d, &prm, 1, NULL, &r, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "motion model"));
    drive3_free(&d);
}

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* the run's position NEES (3 degrees of freedom) is the mean and the median over the steps of
 * e^T P^-1 e, e the estimate's error against the truth and P the particles' mixture covariance
 * (lslam3_position_cov): recomputed here step by step through the filter's own calls, the inverse
 * by cofactors in double; with the rotation oracle the rotation error is nil */
static void the_run_reports_the_position_nees(void **state)
{
    (void)state;
    drive3_t d;
    lslam3_params_t prm;
    drive3_result_t r;
    char err[256];
    known_run("3d-noloop", 2, 7, &d, &prm, &r);
    lslam3_filter_t *f = calloc(1, sizeof(*f));
    double *q = calloc(d.n, sizeof(double));
    assert_non_null(f);
    assert_non_null(q);
    float p0[3], R0[9];
    for (int i = 0; i < 3; i++) p0[i] = (float)d.p[0][i];
    for (int i = 0; i < 9; i++) R0[i] = (float)d.R[0][i];
    assert_int_equal(lslam3_init(f, &prm, p0, R0, 7), LSLAM_OK);
    size_t nq = 0;
    double sum = 0.0;
    for (size_t k = 0; k < d.n; k++) {
        assert_int_equal(lslam3_control(f, d.t_us[k], d.u[k]), LSLAM_OK);
        if (d.count[k] > 0)
            assert_int_equal(d.pts != NULL ? lslam3_observe_points(f, d.t_us[k], &d.pts[d.first[k]], d.count[k], NULL)
                                           : lslam3_observe(f, d.t_us[k], &d.sph[d.first[k]], d.count[k], NULL),
                             LSLAM_OK);
        float p[3], P[6];
        assert_int_equal(lslam3_estimate(f, p, NULL), LSLAM_OK);
        assert_int_equal(lslam3_position_cov(f, P), LSLAM_OK);
        const double e[3] = {(double)p[0] - d.p[k][0], (double)p[1] - d.p[k][1], (double)p[2] - d.p[k][2]};
        const double a = P[0], b = P[1], cc = P[2], dd = P[3], ee = P[4], ff = P[5];
        const double c00 = dd * ff - ee * ee, c01 = cc * ee - b * ff, c02 = b * ee - cc * dd;
        const double c11 = a * ff - cc * cc, c12 = b * cc - a * ee, c22 = a * dd - b * b;
        const double det = a * c00 + b * c01 + cc * c02;
        if (!(det > 0.0) || !(a > 0.0) || !(c22 > 0.0)) continue; /* not positive definite: not scored */
        const double v = (e[0] * (c00 * e[0] + c01 * e[1] + c02 * e[2]) + e[1] * (c01 * e[0] + c11 * e[1] + c12 * e[2]) +
                          e[2] * (c02 * e[0] + c12 * e[1] + c22 * e[2])) / det;
        q[nq++] = v;
        sum += v;
    }
    assert_true(nq > d.n / 2);
    qsort(q, nq, sizeof(double), cmp_double);
    const double median = nq % 2 ? q[nq / 2] : 0.5 * (q[nq / 2 - 1] + q[nq / 2]);
    print_message("  NEES mean %.4f (the run's %.4f), median %.4f (%.4f) over %zu steps\n", sum / (double)nq,
                  r.nees_mean, median, r.nees_median, nq);
    assert_float_equal(r.nees_mean, sum / (double)nq, 1e-6 * (sum / (double)nq));
    assert_float_equal(r.nees_median, median, 1e-6 * median);
    /* the map's score: the true landmarks some step observed, against the heaviest particle's map */
    unsigned char *seen = calloc(d.n_lm, 1);
    double *tl = calloc(3 * d.n_lm, sizeof(double));
    assert_non_null(seen);
    assert_non_null(tl);
    for (size_t k = 0; k < d.n; k++)
        for (uint16_t j = 0; j < d.count[k]; j++) {
            const uint32_t id = d.pts != NULL ? d.pts[d.first[k] + j].id : d.sph[d.first[k] + j].id;
            assert_true(id >= 1 && id <= d.n_lm);
            seen[id - 1] = 1;
        }
    size_t nt = 0;
    for (size_t j = 0; j < d.n_lm; j++)
        if (seen[j]) {
            memcpy(&tl[3 * nt], d.lm[j], 3 * sizeof(double));
            nt++;
        }
    assert_int_equal(r.true_landmarks, nt);
    uint16_t best = 0;
    for (uint16_t i = 1; i < prm.n_particles; i++)
        if (lslam3_log_weight(f, i) > lslam3_log_weight(f, best)) best = i;
    const uint16_t nm = lslam3_landmark_count(f, best);
    assert_int_equal(r.landmarks, nm);
    double *ml = calloc(3 * (size_t)nm + 3, sizeof(double));
    assert_non_null(ml);
    for (uint16_t l = 0; l < nm; l++) {
        float x[3];
        assert_int_equal(lslam3_landmark_get(f, best, l, x, NULL, NULL), LSLAM_OK);
        for (int q = 0; q < 3; q++) ml[3 * l + q] = x[q];
    }
    const double ospa = eval_ospa_d(tl, nt, ml, nm, 3, 1.0, 2.0);
    print_message("  map: %u landmarks for %zu true, OSPA %.4f m (the run's %.4f)\n", nm, nt, ospa, r.map_ospa_m);
    assert_true(ospa > 0.0 && ospa < 1.0);
    assert_float_equal(r.map_ospa_m, ospa, 1e-12);
    free(ml);
    free(tl);
    free(seen);
    /* the rotation oracle: the true rotation at every step */
    drive3_result_t o;
    assert_int_equal(drive3_run_traced(&d, &prm, 7, NULL, 1, NULL, &o, NULL, err, sizeof(err)), 0);
    assert_true(o.rot_err_mean_deg < 1e-3 && r.rot_err_mean_deg > 0.1);
    assert_true(o.pos_err_mean < r.pos_err_mean);
    free(q);
    free(f);
    drive3_free(&d);
}

/* The impairments (sim3_make_impaired; docs/simulator.md): all zero is the clean drive to the bit;
 * missed detections keep p_detect of the observations, each kept one the clean drive's (same
 * errors), the controls unchanged; false detections come at the Poisson mean per scan, without
 * a landmark's id, inside the laser's range and both half-angles of its view; outliers are
 * outlier_p of the observations, their errors outlier_k x the sigmas; every angle a sensor's
 * (azimuth within +-180 deg, elevation within +-90); values out of range refused. */
static void impairments_are_what_they_say(void **state)
{
    (void)state;
    drive3_t c0, d;
    sim3_config_t cc, dc;
    sim3_info_t ci, di;
    char err[256];
    make("3d-loop64", 3, &c0, &cc, &ci);
    const sim3_impair_t none = {0.0, 0.0, 0.0, 0.0, 0.0};
    assert_int_equal(sim3_make_impaired("3d-loop64", 3, &none, &d, &dc, &di, err, sizeof(err)), 0);
    assert_int_equal(d.n_obs, c0.n_obs);
    assert_memory_equal(d.sph, c0.sph, c0.n_obs * sizeof(lslam3_obs_t));
    assert_memory_equal(d.u, c0.u, c0.n * sizeof(c0.u[0]));
    drive3_free(&d);
    for (int kind = 0; kind < 3; kind++) {
        const sim3_impair_t imp = {kind == 1 ? 1.0 : 0.0, kind == 0 ? 0.85 : 0.0, kind == 2 ? 0.05 : 0.0,
                                   kind == 2 ? 6.0 : 0.0, 0.0};
        assert_int_equal(sim3_make_impaired("3d-loop64", 3, &imp, &d, &dc, &di, err, sizeof(err)), 0);
        assert_memory_equal(d.u, c0.u, c0.n * sizeof(c0.u[0]));
        size_t kept = 0, same = 0, clutter = 0, far = 0;
        double big = 0.0;
        for (size_t k = 0; k < d.n; k++) {
            for (uint32_t i = d.first[k]; i < d.first[k] + d.count[k]; i++) {
                const lslam3_obs_t *o = &d.sph[i];
                assert_true(fabs(o->az_rad) <= M_PI + 1e-6 && fabs(o->el_rad) <= 0.5 * M_PI + 1e-6);
                if (o->id == LSLAM_ID_UNKNOWN) {
                    clutter++;
                    assert_true(o->range_m >= 0.3f - 1e-5f && o->range_m <= (float)dc.range_m + 1e-5f);
                    assert_true(fabs(o->az_rad) <= dc.half_fov_rad + 1e-6 && fabs(o->el_rad) <= dc.half_fov_rad + 1e-6);
                    continue;
                }
                kept++;
                for (uint32_t j = c0.first[k]; j < c0.first[k] + c0.count[k]; j++) {
                    if (c0.sph[j].id != o->id) continue;
                    if (memcmp(&c0.sph[j], o, sizeof(*o)) == 0) {
                        same++;
                    } else {
                        far++;
                        big += fabs((double)(o->az_rad - c0.sph[j].az_rad)) / dc.sigma_az_rad;
                    }
                }
            }
        }
        print_message("  impairment %d: %zu of %zu kept, %zu the clean ones, %zu false (%.3f a scan), %zu outliers\n",
                      kind, kept, c0.n_obs, same, clutter, (double)clutter / (double)(d.n - 1), di.outliers);
        if (kind == 0) {
            assert_true(kept > 0.83 * (double)c0.n_obs && kept < 0.87 * (double)c0.n_obs);
            assert_int_equal(di.missed, c0.n_obs - kept);
            assert_int_equal(same, kept);
        } else if (kind == 1) {
            assert_int_equal(kept, c0.n_obs);
            assert_int_equal(same, kept);
            assert_int_equal(clutter, di.clutter + 0u);
            assert_true((double)clutter > 0.9 * (double)(d.n - 1) && (double)clutter < 1.1 * (double)(d.n - 1));
        } else {
            assert_int_equal(kept, c0.n_obs);
            assert_int_equal(clutter, 0);
            assert_int_equal(far, di.outliers);
            assert_true((double)far > 0.04 * (double)kept && (double)far < 0.06 * (double)kept);
            /* |6 sigma N(0,1) - sigma N(0,1)| averages about 6 sqrt(2 / pi) ~ 4.8 sigmas */
            assert_true(big / (double)far > 3.5 && big / (double)far < 6.0);
        }
        drive3_free(&d);
    }
    /* the misses persist (miss_persist): of the landmarks in view at two scans in a row (those
     * the clean drive observes), one seen at the first is missed at the second with 1 - p_detect,
     * one missed with miss_persist */
    for (int on = 0; on < 2; on++) {
        const sim3_impair_t imp = {0.0, 0.9, 0.0, 0.0, on ? 0.7 : 0.0};
        assert_int_equal(sim3_make_impaired("3d-loop64", 3, &imp, &d, &dc, &di, err, sizeof(err)), 0);
        assert_memory_equal(d.u, c0.u, c0.n * sizeof(c0.u[0]));
        size_t n[2] = {0, 0}, missed[2] = {0, 0}; /* after a sighting, after a miss */
        for (size_t k = 2; k < d.n; k++) {
            for (uint32_t j = c0.first[k]; j < c0.first[k] + c0.count[k]; j++) {
                const uint32_t id = c0.sph[j].id;
                int before = 0, now = 0, was_seen = 0;
                for (uint32_t q = c0.first[k - 1]; q < c0.first[k - 1] + c0.count[k - 1]; q++) before |= c0.sph[q].id == id;
                for (uint32_t q = d.first[k - 1]; q < d.first[k - 1] + d.count[k - 1]; q++) was_seen |= d.sph[q].id == id;
                for (uint32_t q = d.first[k]; q < d.first[k] + d.count[k]; q++) now |= d.sph[q].id == id;
                if (!before) continue;
                n[!was_seen]++;
                missed[!was_seen] += !now;
            }
        }
        const double after_seen = (double)missed[0] / (double)n[0], after_miss = (double)missed[1] / (double)n[1];
        const double want = on ? 0.7 : 0.1;
        print_message("  miss_persist %.1f: a miss after a sighting %.3f (%zu), after a miss %.3f (%zu)\n", imp.miss_persist,
                      after_seen, n[0], after_miss, n[1]);
        assert_true(n[0] > 3000 && n[1] > 300);
        assert_true(fabs(after_seen - 0.1) < 5.0 * sqrt(0.09 / (double)n[0]) + 0.01);
        assert_true(fabs(after_miss - want) < 5.0 * sqrt(want * (1.0 - want) / (double)n[1]) + 0.01);
        drive3_free(&d);
    }
    /* nothing is missed before the first scan: with Q 0.99 it keeps P of the clean drive's */
    const sim3_impair_t sticky = {0.0, 0.9, 0.0, 0.0, 0.99};
    assert_int_equal(sim3_make_impaired("3d-loop64", 3, &sticky, &d, &dc, &di, err, sizeof(err)), 0);
    print_message("  the first scan: %u of the clean drive's %u\n", (unsigned)d.count[1], (unsigned)c0.count[1]);
    assert_true(c0.count[1] >= 5 && 2u * d.count[1] > c0.count[1]);
    drive3_free(&d);
    const sim3_impair_t bad = {0.0, 1.5, 0.0, 0.0, 0.0};
    assert_int_equal(sim3_make_impaired("3d-loop64", 3, &bad, &d, &dc, &di, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "out of range"));
    const sim3_impair_t bad_persist = {0.0, 0.9, 0.0, 0.0, 1.0};
    assert_int_equal(sim3_make_impaired("3d-loop64", 3, &bad_persist, &d, &dc, &di, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "miss_persist [0, 1)"));
    drive3_free(&c0);
}

/* one line of a 6-DoF run's trace (drive3_trace_step), read back: the spread is the weighted
 * RMS of the angle between each particle's rotation and the estimate's, in degrees - particles
 * turned 0, +2 and -1 deg about z, weighing 1, 0.5 and 0.25 */
static void the_trace_line_of_a_6dof_set(void **state)
{
    (void)state;
    lslam3_filter_t *f = calloc(1, sizeof(*f));
    assert_non_null(f);
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.n_particles = 3;
    const float p0[3] = {0.0f, 0.0f, 0.0f};
    const float I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    assert_int_equal(lslam3_init(f, &prm, p0, I, 1), LSLAM_OK);
    const double ang[3] = {0.0, 2.0, -1.0};
    const double w[3] = {1.0, 0.5, 0.25};
    for (int i = 0; i < 3; i++) {
        const double a = ang[i] * M_PI / 180.0;
        const float R[9] = {(float)cos(a), (float)-sin(a), 0, (float)sin(a), (float)cos(a), 0, 0, 0, 1};
        memcpy(f->particle[i].R, R, sizeof(R));
        f->pf.logw[i] = (float)log(w[i]);
    }
    lslam_step_report_t rep;
    memset(&rep, 0, sizeof(rep));
    rep.n_obs = 4;
    rep.ess = 3.0f;
    trace_buf_t b;
    assert_int_equal(trace_buf_alloc(&b, 3), 0);
    FILE *fp = tmpfile();
    assert_non_null(fp);
    drive3_trace_step(fp, f, 3, 2000000, &rep, I, 4.5, &b);
    trace_buf_free(&b);
    rewind(fp);
    double t, ess, spread, nees;
    unsigned n_obs, matched, new_lm, ignored, resampled, survivors;
    assert_int_equal(fscanf(fp, "%lf %u %u %u %u %lf %u %u %lf %lf", &t, &n_obs, &matched, &new_lm, &ignored, &ess,
                            &resampled, &survivors, &spread, &nees),
                     10);
    fclose(fp);
    assert_int_equal(n_obs, 4);
    assert_int_equal(survivors, 3);
    assert_float_equal(spread, sqrt((0.5 * 4.0 + 0.25 * 1.0) / 1.75), 2e-3);
    assert_float_equal(nees, 4.5, 1e-9);
    free(f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_run_reports_the_position_nees),
        cmocka_unit_test(scenarios_have_the_papers_geometry),
        cmocka_unit_test(observations_and_controls_carry_the_stated_noise),
        cmocka_unit_test(seed_draws_only_the_noise),
        cmocka_unit_test(run_scores_against_the_truth),
        cmocka_unit_test(impairments_are_what_they_say),
        cmocka_unit_test(the_trace_line_of_a_6dof_set),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
