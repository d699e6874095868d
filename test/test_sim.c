/* The planar simulator's realism (docs/simulator.md): each failing of a real sensor does what it
 * says, measured on the drive against its own truth - false detections at their rate and marked
 * with no landmark's id, missed detections at their rate, outliers at their rate and size, errors
 * correlated over their time, stops where the odometry reports its bias - and with every option
 * off the drive is the clean one to the bit (its random stream untouched). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "geom.h"
#include "log.h"
#include "sim.h"

static void scenario(const char *name, sim_config_t *c)
{
    char err[256];
    assert_int_equal(sim_scenario(name, NULL, NULL, c, err, sizeof(err)), 0);
}

/* the clean scenario: the realism off */
static void clean(sim_config_t *c)
{
    c->clutter = 0.0;
    c->p_detect = 1.0;
    c->outlier_p = c->outlier_k = 0.0;
    c->corr_s = 0.0;
    c->stop_s = 0.0;
    c->bias_v = c->bias_u1 = 0.0;
}

static int same_drive(const drive_log_t *a, const drive_log_t *b)
{
    if (a->n_ev != b->n_ev || a->n_obs != b->n_obs) return 0;
    for (size_t i = 0; i < a->n_ev; i++) {
        const log_event_t *x = &a->ev[i], *y = &b->ev[i];
        if (x->t_us != y->t_us || x->kind != y->kind || x->v_mps != y->v_mps || x->u1 != y->u1 || x->n_obs != y->n_obs)
            return 0;
    }
    for (size_t k = 0; k < a->n_obs; k++) {
        if (a->obs[k].range_m != b->obs[k].range_m || a->obs[k].bearing_rad != b->obs[k].bearing_rad ||
            a->obs[k].id != b->obs[k].id)
            return 0;
    }
    return 1;
}

/* an observation's error against the truth of its scan: range and bearing */
static void obs_error(const drive_log_t *g, const log_event_t *e, const lslam_obs_t *o, double *dr, double *db)
{
    const double dx = g->lm[o->id].x - e->tx, dy = g->lm[o->id].y - e->ty;
    *dr = (double)o->range_m - sqrt(dx * dx + dy * dy);
    *db = geom_wrap((double)o->bearing_rad - geom_wrap(atan2(dy, dx) - e->tphi));
}

static void every_option_off_is_the_clean_drive(void **state)
{
    (void)state;
    sim_config_t a, b;
    scenario("planar-paper", &a);
    scenario("planar-paper", &b);
    a.laps = b.laps = 1;
    clean(&b); /* written out: the same as the scenario's own zeros */
    b.p_detect = 0.0; /* read as 1 */
    drive_log_t ga, gb;
    assert_int_equal(sim_run(&a, 5, &ga), 0);
    assert_int_equal(sim_run(&b, 5, &gb), 0);
    assert_true(same_drive(&ga, &gb));
    /* and the clutter's stream is its own: the landmarks' observations are the clean ones */
    b.clutter = 3.0;
    log_free(&gb);
    assert_int_equal(sim_run(&b, 5, &gb), 0);
    size_t k = 0, extra = 0;
    for (size_t i = 0; i < gb.n_obs; i++) {
        if (gb.obs[i].id == LSLAM_ID_UNKNOWN) {
            extra++;
            continue;
        }
        /* the real ones in the same order within each scan (both sorted by bearing) */
        while (k < ga.n_obs && ga.obs[k].id != gb.obs[i].id) k++;
        assert_true(k < ga.n_obs);
        assert_true(ga.obs[k].range_m == gb.obs[i].range_m && ga.obs[k].bearing_rad == gb.obs[i].bearing_rad);
        k++;
    }
    assert_int_equal(gb.n_obs - extra, ga.n_obs);
    /* missed detections, outliers and correlated errors leave the odometry the clean drive's */
    b.clutter = 0.0;
    b.p_detect = 0.7;
    b.outlier_p = 0.2;
    b.outlier_k = 5.0;
    b.corr_s = 1.0;
    log_free(&gb);
    assert_int_equal(sim_run(&b, 5, &gb), 0);
    size_t ctl = 0;
    for (size_t i = 0, j = 0; i < ga.n_ev; i++) {
        if (ga.ev[i].kind != 'C') continue;
        while (j < gb.n_ev && gb.ev[j].kind != 'C') j++;
        assert_true(j < gb.n_ev && gb.ev[j].t_us == ga.ev[i].t_us && gb.ev[j].v_mps == ga.ev[i].v_mps &&
                    gb.ev[j].u1 == ga.ev[i].u1);
        j++;
        ctl++;
    }
    assert_true(ctl > 1000);
    log_free(&ga);
    log_free(&gb);
    sim_config_free(&a);
    sim_config_free(&b);
}

static void false_and_missed_detections_at_their_rates(void **state)
{
    (void)state;
    sim_config_t c;
    scenario("planar-paper", &c);
    c.laps = 2;
    drive_log_t g0, g;
    assert_int_equal(sim_run(&c, 3, &g0), 0);
    c.clutter = 2.0;
    c.p_detect = 0.6;
    assert_int_equal(sim_run(&c, 3, &g), 0);
    size_t scans = 0, clutter = 0, real = 0, inside = 1;
    for (size_t i = 0; i < g.n_ev; i++) {
        const log_event_t *e = &g.ev[i];
        if (e->kind != 'O') continue;
        scans++;
        for (uint16_t q = 0; q < e->n_obs; q++) {
            const lslam_obs_t *o = &g.obs[e->obs_first + q];
            if (o->id == LSLAM_ID_UNKNOWN) {
                clutter++;
                /* uniform in the field of view and the range */
                inside = inside && o->range_m >= 0.3f && o->range_m <= (float)c.max_range &&
                         fabs(o->bearing_rad) <= 0.5 * c.fov + 1e-6;
            } else {
                real++;
            }
        }
    }
    const double rate = (double)clutter / (double)scans;
    /* 903 scans of a Poisson(2): the mean within 5 standard errors */
    assert_true(fabs(rate - 2.0) < 5.0 * sqrt(2.0 / (double)scans));
    assert_true(inside);
    const double kept = (double)real / (double)g0.n_obs;
    assert_true(fabs(kept - 0.6) < 5.0 * sqrt(0.24 / (double)g0.n_obs));
    log_free(&g0);
    log_free(&g);
    sim_config_free(&c);
}

/* the misses of scan after scan (--miss-persist Q, with --p-detect P): of the landmarks in view
 * at two scans in a row (by the truth's pose, the sensor's range and field of view), one seen at
 * the first is missed at the second with 1 - P, one missed with Q (with Q off, 1 - P as well) */
static void misses_persist_as_asked(void **state)
{
    (void)state;
    sim_config_t c;
    scenario("planar-paper", &c);
    c.laps = 2;
    c.p_detect = 0.9;
    for (int on = 0; on < 2; on++) {
        c.miss_persist = on ? 0.7 : 0.0;
        drive_log_t g;
        assert_int_equal(sim_run(&c, 8, &g), 0);
        static signed char prev[512]; /* -1 not in view, 0 missed, 1 seen at the previous scan */
        assert_true(c.n_lm <= 512);
        memset(prev, -1, sizeof(prev));
        size_t n[2] = {0, 0}, missed[2] = {0, 0}; /* after a sighting, after a miss */
        for (size_t i = 0; i < g.n_ev; i++) {
            const log_event_t *e = &g.ev[i];
            if (e->kind != 'O') continue;
            assert_true(e->has_truth);
            if (e->n_obs >= LSLAM_MAX_OBS) { /* a scan cut to the core's capacity drops landmarks */
                memset(prev, -1, sizeof(prev));
                continue;
            }
            for (size_t l = 0; l < c.n_lm; l++) {
                const double dx = c.lm[l][0] - e->tx, dy = c.lm[l][1] - e->ty;
                const double b = remainder(atan2(dy, dx) - e->tphi, 2.0 * M_PI);
                if (sqrt(dx * dx + dy * dy) > c.max_range || fabs(b) > 0.5 * c.fov) {
                    prev[l] = -1;
                    continue;
                }
                int seen = 0;
                for (uint16_t q = 0; q < e->n_obs && !seen; q++) { /* ids: the map's index */
                    seen = g.obs[e->obs_first + q].id == (uint32_t)l;
                }
                if (prev[l] >= 0) {
                    n[prev[l] == 0]++;
                    missed[prev[l] == 0] += !seen;
                }
                prev[l] = (signed char)seen;
            }
        }
        const double after_seen = (double)missed[0] / (double)n[0], after_miss = (double)missed[1] / (double)n[1];
        const double want = on ? 0.7 : 0.1;
        print_message("  miss_persist %.1f: a miss after a sighting %.3f (%zu), after a miss %.3f (%zu)\n",
                      c.miss_persist, after_seen, n[0], after_miss, n[1]);
        assert_true(n[0] > 3000 && n[1] > 300);
        assert_true(fabs(after_seen - 0.1) < 5.0 * sqrt(0.09 / (double)n[0]) + 0.01);
        assert_true(fabs(after_miss - want) < 5.0 * sqrt(want * (1.0 - want) / (double)n[1]) + 0.01);
        log_free(&g);
    }
    /* nothing is missed before the first scan: with Q 0.99 the first scans keep P of what the
     * clean drive sees there (not 1 - Q) */
    c.p_detect = 0.0;
    c.miss_persist = 0.0;
    drive_log_t g0, g1;
    assert_int_equal(sim_run(&c, 8, &g0), 0);
    c.p_detect = 0.9;
    c.miss_persist = 0.99;
    assert_int_equal(sim_run(&c, 8, &g1), 0);
    size_t first0 = 0, first1 = 0;
    for (size_t i = 0, k = 0; i < g0.n_ev && k < 1; i++) {
        if (g0.ev[i].kind == 'O') first0 = g0.ev[i].n_obs, k++;
    }
    for (size_t i = 0, k = 0; i < g1.n_ev && k < 1; i++) {
        if (g1.ev[i].kind == 'O') first1 = g1.ev[i].n_obs, k++;
    }
    print_message("  the first scan: %zu of the clean drive's %zu\n", first1, first0);
    assert_true(first0 >= 5 && 2 * first1 > first0);
    log_free(&g0);
    log_free(&g1);
    sim_config_free(&c);
}

static void outliers_at_their_rate_and_size(void **state)
{
    (void)state;
    sim_config_t c;
    scenario("planar-paper", &c);
    c.laps = 2;
    c.outlier_p = 0.1;
    c.outlier_k = 10.0;
    drive_log_t g;
    assert_int_equal(sim_run(&c, 4, &g), 0);
    size_t n = 0, far = 0;
    double s2 = 0.0;
    for (size_t i = 0; i < g.n_ev; i++) {
        const log_event_t *e = &g.ev[i];
        if (e->kind != 'O') continue;
        for (uint16_t q = 0; q < e->n_obs; q++) {
            double dr, db;
            obs_error(&g, e, &g.obs[e->obs_first + q], &dr, &db);
            n++;
            /* beyond 4 sigma: an outlier nearly always (10 sigma), a clean error almost never */
            if (fabs(dr) > 4.0 * c.sigma_range) far++;
            if (fabs(dr) > 4.0 * c.sigma_range) s2 += dr * dr;
        }
    }
    /* P(|N(0, 10^2)| > 4) = 0.69: 0.1 x 0.69 of the observations */
    const double share = (double)far / (double)n;
    assert_true(fabs(share - 0.069) < 0.015);
    /* their size: the rms beyond 4 sigma is about 10 sigma (11.2 for the tail of N(0, 10^2)) */
    const double rms = sqrt(s2 / (double)far) / c.sigma_range;
    assert_true(rms > 9.0 && rms < 13.5);
    log_free(&g);
    sim_config_free(&c);
}

static void errors_correlated_over_their_time(void **state)
{
    (void)state;
    sim_config_t c;
    scenario("planar-paper", &c);
    c.laps = 2;
    /* the lag-1 correlation of a landmark's range error between its sightings 0.2 s apart:
     * exp(-0.2 / T) for T = 2 s (0.905), ~0 when white */
    for (int corr = 0; corr <= 1; corr++) {
        c.corr_s = corr ? 2.0 : 0.0;
        drive_log_t g;
        assert_int_equal(sim_run(&c, 6, &g), 0);
        static double last[512];
        static int64_t last_t[512];
        for (size_t i = 0; i < g.n_lm && i < 512; i++) last_t[i] = -1;
        double sxy = 0.0, sxx = 0.0, syy = 0.0;
        size_t pairs = 0, all = 0;
        double s2 = 0.0;
        for (size_t i = 0; i < g.n_ev; i++) {
            const log_event_t *e = &g.ev[i];
            if (e->kind != 'O') continue;
            for (uint16_t q = 0; q < e->n_obs; q++) {
                const lslam_obs_t *o = &g.obs[e->obs_first + q];
                double dr, db;
                obs_error(&g, e, o, &dr, &db);
                all++;
                s2 += dr * dr;
                if (last_t[o->id] >= 0 && e->t_us - last_t[o->id] == 200000) {
                    sxy += dr * last[o->id];
                    sxx += last[o->id] * last[o->id];
                    syy += dr * dr;
                    pairs++;
                }
                last[o->id] = dr;
                last_t[o->id] = e->t_us;
            }
        }
        const double rho = sxy / sqrt(sxx * syy);
        assert_true(pairs > 2000);
        if (corr) {
            assert_true(fabs(rho - exp(-0.2 / 2.0)) < 0.03);
        } else {
            assert_true(fabs(rho) < 0.06);
        }
        /* the stationary std stays sigma */
        assert_true(fabs(sqrt(s2 / (double)all) / c.sigma_range - 1.0) < 0.1);
        log_free(&g);
    }
    sim_config_free(&c);
}

static void stops_where_the_odometry_reports_its_bias(void **state)
{
    (void)state;
    sim_config_t c;
    scenario("planar-diffdrive", &c);
    c.laps = 1;
    c.stop_s = 2.0;
    c.bias_v = 0.01;
    c.bias_u1 = 0.005;
    drive_log_t g;
    assert_int_equal(sim_run(&c, 2, &g), 0);
    /* the truth stands still while the odometry reports exactly the bias, 2 s at every waypoint */
    size_t biased = 0, still = 0;
    for (size_t i = 0; i + 1 < g.n_ev; i++) {
        const log_event_t *e = &g.ev[i];
        if (e->kind != 'C') continue;
        if (e->v_mps == 0.01f && e->u1 == 0.005f) {
            biased++;
            /* the next event's truth is where this one's is */
            const log_event_t *nx = &g.ev[i + 1];
            if (fabs(nx->tx - e->tx) < 1e-12 && fabs(nx->ty - e->ty) < 1e-12 && fabs(nx->tphi - e->tphi) < 1e-12) still++;
        }
    }
    const size_t per_stop = (size_t)(2.0 / ((double)c.dt_us * 1e-6) + 0.5);
    /* six waypoints in a lap: a stop at each of the first five, the sixth ends the drive (each
     * stop per_stop samples, one more where the float count of dt falls short of 2 s) */
    assert_true(biased >= 5 * per_stop && biased <= 5 * per_stop + 5);
    assert_int_equal(still, biased);
    log_free(&g);
    sim_config_free(&c);
}

/* planar-indoor: the realism on, 18 landmarks, some of them 0.5-1 m apart */
static void the_indoor_scenario(void **state)
{
    (void)state;
    sim_config_t c;
    scenario("planar-indoor", &c);
    assert_int_equal(c.n_lm, 18);
    assert_int_equal(c.vehicle.motion, LSLAM_MOTION_RATE);
    assert_true(c.clutter > 0.0 && c.p_detect < 1.0 && c.outlier_p > 0.0 && c.corr_s > 0.0 && c.stop_s > 0.0);
    size_t close = 0;
    for (size_t i = 0; i < c.n_lm; i++)
        for (size_t j = i + 1; j < c.n_lm; j++) {
            const double d = hypot(c.lm[i][0] - c.lm[j][0], c.lm[i][1] - c.lm[j][1]);
            assert_true(d >= 0.5);
            close += d <= 1.0;
        }
    assert_true(close >= 4);
    drive_log_t g;
    assert_int_equal(sim_run(&c, 1, &g), 0);
    assert_true(g.n_ev > 5000);
    log_free(&g);
    sim_config_free(&c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(every_option_off_is_the_clean_drive),
        cmocka_unit_test(false_and_missed_detections_at_their_rates),
        cmocka_unit_test(misses_persist_as_asked),
        cmocka_unit_test(outliers_at_their_rate_and_size),
        cmocka_unit_test(errors_correlated_over_their_time),
        cmocka_unit_test(stops_where_the_odometry_reports_its_bias),
        cmocka_unit_test(the_indoor_scenario),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
