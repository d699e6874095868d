/* The 6-DoF filter's contract (src/filter3.c): refused inputs change nothing and are counted, the
 * parameter check names the field, a full landmark table is counted and loses nothing mapped,
 * rounding repaired and non-finite values faulted, known ids kept, resampling's copies whole -
 * between particles of equal and of different sizes - and the estimate the weighted mean. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "helpers.h"
#include "helpers3.h"
#include "internal3.h"

/* the filter's bytes except its counters */
static int same_but_counters(const lslam3_filter_t *a, const lslam3_filter_t *b)
{
    lslam3_filter_t *x = malloc(sizeof(*x));
    lslam3_filter_t *y = malloc(sizeof(*y));
    memcpy(x, a, sizeof(*x));
    memcpy(y, b, sizeof(*y));
    memset(&x->cnt, 0, sizeof(x->cnt));
    memset(&y->cnt, 0, sizeof(y->cnt));
    const int same = memcmp(x, y, sizeof(*x)) == 0;
    free(x);
    free(y);
    return same;
}

/* the parameter check names the first field it refuses, its value and range, as the planar one;
 * it agrees with lslam3_init; every filter kind but lslam-paper is built */
static void params_check_names_the_field(void **state)
{
    (void)state;
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    lslam_param_error_t why;
    assert_int_equal(lslam3_params_check(&prm, &why), LSLAM_OK);
    assert_null(why.field);
    assert_int_equal(lslam3_params_check(NULL, &why), LSLAM_ERR_ARG);
    const lslam_filter_kind_t built[4] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_EXACT, LSLAM_FILTER_FASTSLAM1,
                                          LSLAM_FILTER_FASTSLAM2};
    for (int i = 0; i < 4; i++) {
        lslam3_params_t p = prm;
        p.kind = built[i];
        assert_int_equal(lslam3_params_check(&p, NULL), LSLAM_OK);
    }
    struct {
        lslam3_params_t p;
        const char *field;
        float lo, hi;
        uint8_t lo_open, hi_open;
    } c[7];
    for (int i = 0; i < 7; i++) {
        c[i].p = prm;
    }
    c[0].p.kind = LSLAM_FILTER_LSLAM_PAPER;
    c[0].field = "kind";
    c[0].lo = 0.0f, c[0].hi = (float)(LSLAM_FILTER_COUNT - 1), c[0].lo_open = 0, c[0].hi_open = 0;
    c[1].p.sigma_range_m = 0.0f;
    c[1].field = "sigma_range_m";
    c[1].lo = 0.0f, c[1].hi = 3.0e38f, c[1].lo_open = 1, c[1].hi_open = 0;
    c[2].p.sigma_w_rps[2] = NAN;
    c[2].field = "sigma_w_rps[2]";
    c[2].lo = 0.0f, c[2].hi = 3.0e38f, c[2].lo_open = 0, c[2].hi_open = 0;
    c[3].p.new_chi2 = prm.gate_chi2 - 1.0f;
    c[3].field = "new_chi2";
    c[3].lo = prm.gate_chi2, c[3].hi = 3.0e38f, c[3].lo_open = 0, c[3].hi_open = 0;
    c[4].p.active_slots = LSLAM3_MAX_ACTIVE + 1;
    c[4].field = "active_slots";
    c[4].lo = 1.0f, c[4].hi = (float)LSLAM3_MAX_ACTIVE, c[4].lo_open = 0, c[4].hi_open = 0;
    c[5].p.ci_w_max = 1.0f;
    c[5].field = "ci_w_max";
    c[5].lo = -3.0e38f, c[5].hi = 1.0f, c[5].lo_open = 0, c[5].hi_open = 1;
    c[6].p.min_obs_range_m = prm.max_obs_range_m * 2.0f;
    c[6].field = "min_obs_range_m";
    c[6].lo = 0.0f, c[6].hi = prm.max_obs_range_m, c[6].lo_open = 0, c[6].hi_open = 0;
    lslam3_filter_t *f = calloc(1, sizeof(*f));
    assert_non_null(f);
    for (int i = 0; i < 7; i++) {
        assert_int_equal(lslam3_params_check(&c[i].p, &why), LSLAM_ERR_CONFIG);
        assert_non_null(why.field);
        assert_string_equal(why.field, c[i].field);
        assert_true(why.min == c[i].lo && why.max == c[i].hi);
        assert_int_equal(why.min_open, c[i].lo_open);
        assert_int_equal(why.max_open, c[i].hi_open);
        assert_int_equal(lslam3_init(f, &c[i].p, k_p0, k_R0, 1), LSLAM_ERR_CONFIG);
    }
    assert_non_null(strstr(c[0].field, "kind"));
    assert_int_equal(lslam3_params_check(&c[0].p, &why), LSLAM_ERR_CONFIG);
    assert_non_null(why.note); /* lslam-paper: planar only */
    free(f);
}

static void bad_inputs_change_nothing(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_filter_t *before = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.n_particles = 5;
    lslam3_obs_t obs[LSLAM3_MAX_OBS + 1];
    const float u_none[6] = {0};
    assert_int_equal(lslam3_control(f, 0, u_none), LSLAM_ERR_STATE);
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
    const float u[6] = {0.5f, 0.1f, 0.05f, 0, 0, 0};
    assert_int_equal(lslam3_control(f, 1000000, u), LSLAM_OK);
    assert_int_equal(lslam3_observe(f, 1100000, obs, some_obs(obs, 6, 0), NULL), LSLAM_OK);
    memcpy(before, f, sizeof(*f));
    const uint32_t rej0 = lslam3_counters(f)->rejected_inputs;
    const float u_nan[6] = {NAN, 0, 0, 0, 0, 0};
    const float u_fast[6] = {1e3f, 0, 0, 0, 0, 0};
    const float u_spin[6] = {0.5f, 100.0f, 0, 0, 0, 0};
    assert_int_equal(lslam3_control(f, 1200000, u_nan), LSLAM_ERR_NUMERIC);
    assert_int_equal(lslam3_control(f, 1200000, u_fast), LSLAM_ERR_LIMIT);
    assert_int_equal(lslam3_control(f, 1200000, u_spin), LSLAM_ERR_LIMIT);
    assert_int_equal(lslam3_control(f, 900000, u), LSLAM_ERR_TIME);
    const float R_bad[9] = {1, 0, 0, 0, NAN, 0, 0, 0, 1};
    assert_int_equal(lslam3_control_aided(f, 1200000, u, R_bad), LSLAM_ERR_NUMERIC);
    assert_int_equal(lslam3_control_aided(f, 1200000, u, NULL), LSLAM_ERR_ARG);
    assert_int_equal(lslam3_observe(f, 1200000, obs, LSLAM3_MAX_OBS + 1, NULL), LSLAM_ERR_CAPACITY);
    assert_int_equal(lslam3_observe(f, 1200000, NULL, 2, NULL), LSLAM_ERR_ARG);
    assert_int_equal(lslam3_observe(f, 1000000, obs, 3, NULL), LSLAM_ERR_TIME);
    some_obs(obs, 3, 0);
    obs[1].range_m = 0.0f;
    assert_int_equal(lslam3_observe(f, 1200000, obs, 3, NULL), LSLAM_ERR_NUMERIC);
    obs[1].range_m = 2.0f;
    obs[2].el_rad = INFINITY;
    assert_int_equal(lslam3_observe(f, 1200000, obs, 3, NULL), LSLAM_ERR_NUMERIC);
    obs[2].el_rad = 0.1f;
    obs[0].range_m = 2e3f;
    assert_int_equal(lslam3_observe(f, 1200000, obs, 3, NULL), LSLAM_ERR_LIMIT);
    obs[0].range_m = 1e-38f; /* nearer than min_obs_range_m: its covariance would underflow */
    assert_int_equal(lslam3_observe(f, 1200000, obs, 3, NULL), LSLAM_ERR_LIMIT);
    obs[0].range_m = 2.0f;
    /* angles outside their domains by more than 5 sigma (3 deg): an elevation past the pole, an
     * azimuth beyond 2 pi */
    obs[2].el_rad = 0.5f * 3.14159265f + 0.3f;
    assert_int_equal(lslam3_observe(f, 1200000, obs, 3, NULL), LSLAM_ERR_NUMERIC);
    obs[2].el_rad = -0.5f * 3.14159265f - 0.3f;
    assert_int_equal(lslam3_observe(f, 1200000, obs, 3, NULL), LSLAM_ERR_NUMERIC);
    obs[2].el_rad = 0.1f;
    obs[1].az_rad = 2.0f * 3.14159265f + 0.3f;
    assert_int_equal(lslam3_observe(f, 1200000, obs, 3, NULL), LSLAM_ERR_NUMERIC);
    obs[1].az_rad = -1e30f;
    assert_int_equal(lslam3_observe(f, 1200000, obs, 3, NULL), LSLAM_ERR_NUMERIC);
    obs[1].az_rad = 0.2f;
    assert_true(same_but_counters(f, before));
    assert_int_equal(lslam3_counters(f)->rejected_inputs - rej0, 15);
    /* a caller of other capacities (test_build has the whole case): the key, and the size, each */
    assert_int_equal(lslam3_init_build(f, &prm, k_p0, k_R0, 1, LSLAM_BUILD_KEY ^ 1u, sizeof(*f)), LSLAM_ERR_BUILD);
    assert_int_equal(lslam3_init_build(f, &prm, k_p0, k_R0, 1, LSLAM_BUILD_KEY, sizeof(*f) - 8u), LSLAM_ERR_BUILD);
    assert_true(same_but_counters(f, before));
    /* parameters: refused whole, the filter untouched */
    lslam3_params_t bad = prm;
    bad.n_particles = 0;
    assert_int_equal(lslam3_init(f, &bad, k_p0, k_R0, 1), LSLAM_ERR_CONFIG);
    bad = prm;
    bad.sigma_range_m = 0.0f;
    assert_int_equal(lslam3_init(f, &bad, k_p0, k_R0, 1), LSLAM_ERR_CONFIG);
    bad = prm;
    bad.motion = 5u;
    assert_int_equal(lslam3_init(f, &bad, k_p0, k_R0, 1), LSLAM_ERR_CONFIG);
    bad = prm;
    bad.sigma_w_rps[2] = NAN;
    assert_int_equal(lslam3_init(f, &bad, k_p0, k_R0, 1), LSLAM_ERR_CONFIG);
    /* the bounded variant's: slots 1..LSLAM3_MAX_ACTIVE, 0 < ci_w_min <= ci_w_max < 1 */
    const struct {
        unsigned kind;
        uint16_t slots;
        float lo, hi;
        uint8_t split;
    } bads[] = {{LSLAM_FILTER_COUNT, 4, 0.05f, 0.95f, 1}, {LSLAM_FILTER_LSLAM_PAPER, 4, 0.05f, 0.95f, 1},
                {0u, 0, 0.05f, 0.95f, 1}, {0u, LSLAM3_MAX_ACTIVE + 1, 0.05f, 0.95f, 1},
                {0u, 4, 0.0f, 0.95f, 1},  {0u, 4, 0.5f, 0.4f, 1},  {0u, 4, 0.05f, 1.0f, 1},
                {0u, 4, NAN, 0.95f, 1},   {0u, 4, 0.05f, 0.95f, 2}};
    for (size_t i = 0; i < sizeof(bads) / sizeof(bads[0]); i++) {
        bad = prm;
        bad.kind = (lslam_filter_kind_t)bads[i].kind;
        bad.active_slots = bads[i].slots;
        bad.ci_w_min = bads[i].lo;
        bad.ci_w_max = bads[i].hi;
        bad.ci_split = bads[i].split;
        assert_int_equal(lslam3_init(f, &bad, k_p0, k_R0, 1), LSLAM_ERR_CONFIG);
    }
    const float p_nan[3] = {0, NAN, 0};
    assert_int_equal(lslam3_init(f, &prm, p_nan, k_R0, 1), LSLAM_ERR_NUMERIC);
    /* matrices that are no rotation: zero, a reflection, a scaled one */
    const float R_zero[9] = {0};
    const float R_mirror[9] = {1, 0, 0, 0, 1, 0, 0, 0, -1};
    const float R_scaled[9] = {2, 0, 0, 0, 2, 0, 0, 0, 2};
    assert_int_equal(lslam3_init(f, &prm, k_p0, R_zero, 1), LSLAM_ERR_NUMERIC);
    assert_int_equal(lslam3_init(f, &prm, k_p0, R_mirror, 1), LSLAM_ERR_NUMERIC);
    assert_int_equal(lslam3_init(f, &prm, k_p0, R_scaled, 1), LSLAM_ERR_NUMERIC);
    assert_true(same_but_counters(f, before));
    const uint32_t rej1 = lslam3_counters(f)->rejected_inputs;
    assert_int_equal(lslam3_control_aided(f, 1200000, u, R_zero), LSLAM_ERR_NUMERIC);
    assert_int_equal(lslam3_control_aided(f, 1200000, u, R_mirror), LSLAM_ERR_NUMERIC);
    /* points: a covariance that is not positive definite, a point beyond reach, time */
    lslam3_point_t pts[2] = {{{1.0f, 0.2f, 0.1f}, {0.01f, 0.0f, 0.0f, 0.01f, 0.0f, 0.01f}, 3u},
                             {{2.0f, -0.2f, 0.3f}, {0.01f, 0.0f, 0.0f, 0.01f, 0.0f, 0.01f}, 4u}};
    pts[1].Q[1] = 0.02f; /* |correlation| > 1 in x-y */
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2, NULL), LSLAM_ERR_NUMERIC);
    pts[1].Q[1] = 0.0f;
    pts[1].Q[5] = -0.01f;
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2, NULL), LSLAM_ERR_NUMERIC);
    pts[1].Q[5] = 0.01f;
    pts[1].z[2] = NAN;
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2, NULL), LSLAM_ERR_NUMERIC);
    pts[1].z[2] = 2e3f;
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2, NULL), LSLAM_ERR_LIMIT);
    const float z1[3] = {pts[1].z[0], pts[1].z[1], pts[1].z[2]};
    pts[1].z[0] = pts[1].z[1] = 0.0f;
    pts[1].z[2] = 0.001f;
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2, NULL), LSLAM_ERR_LIMIT);
    memcpy(pts[1].z, z1, sizeof(z1));
    pts[1].z[2] = 0.3f;
    /* positive definite but one eigenvalue below min_point_sigma_m^2 (1e-8 m^2): along z, and
     * along x - y (a correlation of nearly 1, every variance large) */
    pts[1].Q[5] = 1e-9f;
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2, NULL), LSLAM_ERR_LIMIT);
    pts[1].Q[5] = 0.01f;
    pts[1].Q[1] = 0.01f - 1e-9f;
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2, NULL), LSLAM_ERR_LIMIT);
    pts[1].Q[1] = 0.0f;
    pts[1].Q[3] = 2e6f; /* sigma_y 1.4 km, beyond max_obs_range_m (1 km) */
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2, NULL), LSLAM_ERR_LIMIT);
    pts[1].Q[3] = 0.01f;
    assert_int_equal(lslam3_observe_points(f, 1000000, pts, 2, NULL), LSLAM_ERR_TIME);
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, LSLAM3_MAX_OBS + 1, NULL), LSLAM_ERR_CAPACITY);
    assert_int_equal(lslam3_observe_points(f, 1200000, NULL, 1, NULL), LSLAM_ERR_ARG);
    assert_true(same_but_counters(f, before));
    assert_int_equal(lslam3_counters(f)->rejected_inputs - rej1, 12);
    /* and the valid points go in */
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2, NULL), LSLAM_OK);
    free(f);
    free(before);
}

/* bounded variant, more landmarks than the table holds: the active set stays within its slots,
 * the others are frozen, and past LSLAM3_MAX_LANDMARKS new ones are counted, the mapped ones kept */
static void a_full_landmark_table_is_counted(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.n_particles = 2;
    prm.active_slots = 4;
    prm.known_association = 1;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
    lslam3_obs_t obs[LSLAM3_MAX_OBS];
    uint32_t id = 0;
    int64_t t = 0;
    while (id < LSLAM3_MAX_LANDMARKS + 10u) {
        const uint16_t n = some_obs(obs, 5, id);
        assert_int_equal(lslam3_observe(f, t, obs, n, NULL), LSLAM_OK);
        for (uint16_t i = 0; i < prm.n_particles; i++) assert_true(lslam3_active_count(f, i) <= 4u);
        id += n;
        t += 100000;
    }
    for (uint16_t i = 0; i < prm.n_particles; i++) {
        assert_int_equal(lslam3_landmark_count(f, i), LSLAM3_MAX_LANDMARKS);
        uint32_t lid;
        assert_int_equal(lslam3_landmark_get(f, i, LSLAM3_MAX_LANDMARKS - 1u, NULL, NULL, &lid), LSLAM_OK);
        assert_int_equal(lid, LSLAM3_MAX_LANDMARKS - 1u);
    }
    const lslam3_counters_t *c = lslam3_counters(f);
    assert_int_equal(c->pool_full, (id - LSLAM3_MAX_LANDMARKS) * prm.n_particles);
    /* each scan but the first froze the 4 active ones to make room (its fifth started frozen) */
    assert_int_equal(c->frozen, ((LSLAM3_MAX_LANDMARKS + 4u) / 5u - 1u) * 4u * prm.n_particles);
    free(f);
}

/* the step report's fault bits and figures: each bit set exactly in the step whose counter grew,
 * the figures the counters' growth in the step (the planar filter's report, test_filter) */
static uint8_t observe3_bits(lslam3_filter_t *f, int64_t t, const lslam3_obs_t *o, uint16_t n)
{
    const lslam3_counters_t c0 = f->cnt;
    lslam_step_report_t rep;
    memset(&rep, 0xff, sizeof(rep));
    assert_int_equal(lslam3_observe(f, t, o, n, &rep), LSLAM_OK);
    const lslam3_counters_t *c = &f->cnt;
    assert_int_equal((rep.faults & LSLAM_STEP_NUMERIC_FAULT) != 0, c->numeric_faults != c0.numeric_faults);
    assert_int_equal((rep.faults & LSLAM_STEP_WEIGHT_RESET) != 0, c->weight_resets != c0.weight_resets);
    assert_int_equal((rep.faults & LSLAM_STEP_POOL_FULL) != 0, c->pool_full != c0.pool_full);
    assert_int_equal((rep.faults & LSLAM_STEP_DENSE_FULL) != 0, c->dense_full != c0.dense_full);
    assert_int_equal((rep.faults & LSLAM_STEP_CAPPED) != 0, c->capped != c0.capped);
    assert_int_equal((rep.faults & LSLAM_STEP_PSD_REPAIR) != 0, c->psd_repairs != c0.psd_repairs);
    assert_int_equal((rep.faults & LSLAM_STEP_TIME_GAP) != 0, c->time_gaps != c0.time_gaps);
    assert_int_equal(rep.faults & LSLAM_STEP_OUT_OF_RANGE, 0);
    assert_int_equal(rep.n_obs, n);
    assert_int_equal(rep.resampled, c->resamples - c0.resamples);
    assert_int_equal(rep.matched, c->matched - c0.matched);
    assert_int_equal(rep.new_landmarks, c->new_landmarks - c0.new_landmarks);
    assert_int_equal(rep.ignored, c->ignored - c0.ignored);
    assert_true(rep.ess >= 1.0f - 1e-4f && rep.ess <= (float)f->prm.n_particles + 1e-3f);
    return (uint8_t)(rep.faults & ~LSLAM_STEP_PSD_REPAIR); /* rounding repairs come and go */
}

static void the_step_report_says_what_went_wrong(void **state)
{
    (void)state;
    const lslam_filter_kind_t kinds[4] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_EXACT, LSLAM_FILTER_FASTSLAM1,
                                          LSLAM_FILTER_FASTSLAM2};
    for (int v = 0; v < 4; v++) {
        lslam3_filter_t *f = new_filter3();
        lslam3_params_t prm;
        ring_params(&prm, kinds[v]);
        prm.n_particles = 6;
        prm.max_updates = 1;
        prm.max_gap_ms = 1000;
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 11), LSLAM_OK);
        const float still[6] = {0, 0, 0, 0, 0, 0};
        assert_int_equal(lslam3_control(f, 0, still), LSLAM_OK);
        lslam3_obs_t o[LSLAM3_MAX_OBS];
        const uint16_t n = some_obs(o, 3, 0);
        assert_int_equal(observe3_bits(f, 0, o, n), 0);                           /* three new landmarks */
        assert_int_equal(f->cnt.new_landmarks, 3u * prm.n_particles);
        assert_int_equal(observe3_bits(f, 100000, o, n), LSLAM_STEP_CAPPED);      /* three matches, one used */
        assert_int_equal(observe3_bits(f, 5000000, o, n), LSLAM_STEP_CAPPED | LSLAM_STEP_TIME_GAP); /* 4.9 s */
        assert_int_equal(observe3_bits(f, 5000000, NULL, 0), 0);
        /* a landmark table full: the observations of new landmarks without room */
        uint32_t id = 3;
        int64_t t = 5100000;
        uint8_t seen = 0;
        while (id < LSLAM3_MAX_LANDMARKS + 5u) {
            const uint16_t k = some_obs(o, 5, id);
            seen |= observe3_bits(f, t, o, k);
            id += k;
            t += 100000;
        }
        assert_true((seen & LSLAM_STEP_POOL_FULL) != 0);
        /* every particle faulted: the weights reset, the numeric faults */
        for (uint16_t i = 0; i < prm.n_particles; i++) f->particle[i].R[0] = NAN;
        assert_int_equal(observe3_bits(f, t, o, 1) & (LSLAM_STEP_NUMERIC_FAULT | LSLAM_STEP_WEIGHT_RESET),
                         LSLAM_STEP_NUMERIC_FAULT | LSLAM_STEP_WEIGHT_RESET);
        assert_int_equal(f->cnt.weight_resets, 1u);
        free(f);
    }
    /* the ignore band (gate 1 < d2 < new 1e4): the step's ignored ones, not the run's */
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    ring_params(&prm, LSLAM_FILTER_LSLAM);
    prm.known_association = 0;
    prm.gate_chi2 = 1.0f;
    prm.new_chi2 = 1e4f;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 11), LSLAM_OK);
    lslam3_obs_t o[LSLAM3_MAX_OBS];
    const uint16_t n = some_obs(o, 3, 0);
    for (uint16_t q = 0; q < n; q++) o[q].id = LSLAM_ID_UNKNOWN;
    assert_int_equal(observe3_bits(f, 0, o, n), 0);
    for (int s = 1; s <= 2; s++) {
        for (uint16_t q = 0; q < n; q++) o[q].range_m += 0.3f; /* off the landmarks, within the new bound */
        lslam_step_report_t rep;
        assert_int_equal(lslam3_observe(f, s * 100000, o, n, &rep), LSLAM_OK);
        assert_int_equal(rep.ignored, 3u * prm.n_particles);
        assert_int_equal(f->cnt.ignored, (uint32_t)s * 3u * prm.n_particles);
        for (uint16_t q = 0; q < n; q++) o[q].range_m -= 0.3f;
    }
    free(f);
}

/* the matched counter, as the planar one: every match counted, whether it updates (updates) or
 * is left out by max_updates (capped) */
static void matches_are_counted_as_in_the_planar_filter(void **state)
{
    (void)state;
    const lslam_filter_kind_t kinds[3] = {LSLAM_FILTER_FASTSLAM1, LSLAM_FILTER_LSLAM_EXACT, LSLAM_FILTER_FASTSLAM2};
    for (int v = 0; v < 3; v++) {
        for (uint16_t cap = 0; cap <= 2; cap = (uint16_t)(cap + 2)) {
            lslam3_filter_t *f = new_filter3();
            lslam3_params_t prm;
            ring_params(&prm, kinds[v]);
            prm.max_updates = cap;
            assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 5), LSLAM_OK);
            ring_drive(f, 40, 0, NULL, NULL);
            const lslam3_counters_t *c = lslam3_counters(f);
            assert_true(c->updates > 0u);
            assert_int_equal(c->matched, c->updates + c->capped + c->dense_full);
            assert_int_equal(c->capped > 0u, cap > 0u);
            free(f);
        }
    }
}

/* the check after a particle's scan: a variance that float rounding left negative (here put
 * there, in the dense filter and in a frozen landmark) is set to 0 and counted; a value that is
 * not finite faults its particle, which resampling then replaces */
static void a_scan_repairs_rounding_and_faults_non_finite(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    ring_params(&prm, LSLAM_FILTER_LSLAM);
    prm.n_particles = 3;
    prm.active_slots = 3; /* of the 5 landmarks of the first scan, 3 and 4 start frozen */
    prm.rotation_proposal = 0; /* its conditioning would move the variances put in below */
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 5), LSLAM_OK);
    lslam3_obs_t obs[8];
    const float u[6] = {0.5f, 0.0f, 0.0f, 0, 0, 0};
    assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
    assert_int_equal(lslam3_observe(f, 100000, obs, some_obs(obs, 5, 0), NULL), LSLAM_OK);
    const lslam3_counters_t *c = lslam3_counters(f);
    assert_int_equal(c->psd_repairs, 0);
    lslam3_particle_t *p0 = &f->particle[0];
    assert_int_not_equal(p0->lm[0].slot, LSLAM_NONE);
    assert_int_equal(p0->lm[3].slot, LSLAM_NONE);
    const size_t a = 3u + 3u * p0->lm[0].slot + 1u; /* landmark 0's y in the dense state */
    p0->P[packed_index(LSLAM3_DENSE_DIM, a, a)] = -1e-9f;
    p0->lm[3].P[3] = -1e-9f;
    assert_int_equal(lslam3_observe(f, 200000, NULL, 0, NULL), LSLAM_OK);
    assert_int_equal(c->resamples, 0);
    assert_true(p0->P[packed_index(LSLAM3_DENSE_DIM, a, a)] == 0.0f);
    assert_true(p0->lm[3].P[3] == 0.0f);
    assert_int_equal(c->psd_repairs, 2);
    assert_int_equal(c->numeric_faults, 0);
    /* a frozen landmark's mean overflowed in particle 1: it faults, resampling drops it */
    const uint32_t res0 = c->resamples;
    f->particle[1].lm[4].m[0] = INFINITY;
    assert_int_equal(lslam3_observe(f, 300000, NULL, 0, NULL), LSLAM_OK);
    assert_int_equal(c->numeric_faults, 1);
    assert_int_equal(c->resamples, res0 + 1u);
    for (uint16_t i = 0; i < prm.n_particles; i++) {
        for (uint16_t l = 0; l < lslam3_landmark_count(f, i); l++) {
            float m[3], P[6];
            assert_int_equal(lslam3_landmark_get(f, i, l, m, P, NULL), LSLAM_OK);
            for (int q = 0; q < 3; q++) assert_true(isfinite(m[q]));
        }
    }
    free(f);
}

/* known association: an observation without an id starts a landmark that no id can reach (the
 * filter's numbering would collide with the real ids), and an id seen twice in the scan that
 * starts it is one landmark */
static void known_ids_stay_the_datas(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.n_particles = 1;
    prm.known_association = 1;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
    lslam3_obs_t o[2] = {{5.0f, 0.0f, 0.0f, LSLAM_ID_UNKNOWN}, {2.0f, 0.8f, 0.1f, 1u}};
    assert_int_equal(lslam3_observe(f, 0, o, 2, NULL), LSLAM_OK);
    assert_int_equal(lslam3_landmark_count(f, 0), 2);
    uint32_t id0, id1;
    lslam3_landmark_get(f, 0, 0, NULL, NULL, &id0);
    lslam3_landmark_get(f, 0, 1, NULL, NULL, &id1);
    assert_true(id0 == LSLAM_ID_UNKNOWN && id1 == 1u);
    /* marker 1 again, far from the id-less landmark: it updates its own */
    float m0[3], m1[3];
    lslam3_landmark_get(f, 0, 0, m0, NULL, NULL);
    assert_int_equal(lslam3_observe(f, 100000, &o[1], 1, NULL), LSLAM_OK);
    float m0b[3];
    lslam3_landmark_get(f, 0, 0, m0b, NULL, NULL);
    lslam3_landmark_get(f, 0, 1, m1, NULL, NULL);
    assert_memory_equal(m0, m0b, sizeof(m0));
    assert_int_equal(lslam3_counters(f)->updates, 1);
    /* id 9 twice in the scan that starts it: one landmark, the second observation ignored */
    lslam3_obs_t d[2] = {{3.0f, -0.5f, 0.2f, 9u}, {3.1f, -0.52f, 0.21f, 9u}};
    assert_int_equal(lslam3_observe(f, 200000, d, 2, NULL), LSLAM_OK);
    assert_int_equal(lslam3_landmark_count(f, 0), 3);
    assert_int_equal(lslam3_counters(f)->ignored, 1);
    free(f);
}

/* the scan's association as each particle's history made it (lslam3_obs_landmark): under known
 * association the data's id of the landmark matched or started, nothing for an observation
 * ignored; bad indices nothing */
static void the_scans_association_is_recorded(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.n_particles = 2;
    prm.known_association = 1;
    assert_int_equal(lslam3_obs_landmark(f, 0, 0), LSLAM_ID_UNKNOWN); /* not initialised */
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
    assert_int_equal(lslam3_obs_landmark(f, 0, 0), LSLAM_ID_UNKNOWN); /* no scan yet */
    lslam3_obs_t o[3] = {{5.0f, 0.0f, 0.0f, 4u}, {2.0f, 0.8f, 0.1f, 1u}, {2.05f, 0.81f, 0.1f, 1u}};
    assert_int_equal(lslam3_observe(f, 0, o, 3, NULL), LSLAM_OK);
    for (uint16_t i = 0; i < 2; i++) {
        assert_int_equal(lslam3_obs_landmark(f, i, 0), 4u);
        assert_int_equal(lslam3_obs_landmark(f, i, 1), 1u);
        assert_int_equal(lslam3_obs_landmark(f, i, 2), LSLAM_ID_UNKNOWN); /* id 1 again: ignored */
        assert_int_equal(lslam3_obs_landmark(f, i, 3), LSLAM_ID_UNKNOWN); /* past the scan */
    }
    assert_int_equal(lslam3_obs_landmark(f, 2, 0), LSLAM_ID_UNKNOWN); /* no such particle */
    assert_int_equal(lslam3_obs_landmark(NULL, 0, 0), LSLAM_ID_UNKNOWN);
    /* the next scan's record replaces it: marker 4 matched, and the scan is one long */
    assert_int_equal(lslam3_observe(f, 100000, &o[0], 1, NULL), LSLAM_OK);
    assert_int_equal(lslam3_obs_landmark(f, 0, 0), 4u);
    assert_int_equal(lslam3_obs_landmark(f, 0, 1), LSLAM_ID_UNKNOWN);
    free(f);
}

/* under unknown association each particle's record names landmarks of its own map - after
 * resampling too, when the record must follow the state it was copied with (the filter's ids
 * are issued once: another lineage's record names ids this particle does not hold), in every
 * variant */
typedef struct {
    int checked, resampled;
} rec_ctx_t;

static void records_name_own_landmarks(lslam3_filter_t *f, int k, void *vctx)
{
    (void)k;
    rec_ctx_t *c = vctx;
    c->resampled = (int)lslam3_counters(f)->resamples;
    for (uint16_t i = 0; i < f->prm.n_particles; i++) {
        for (uint16_t q = 0; q < f->n_last_obs; q++) {
            const uint32_t fid = lslam3_obs_landmark(f, i, q);
            if (fid == LSLAM_ID_UNKNOWN) continue;
            int found = 0;
            for (uint16_t l = 0; l < lslam3_landmark_count(f, i) && !found; l++) {
                uint32_t id;
                assert_int_equal(lslam3_landmark_get(f, i, l, NULL, NULL, &id), LSLAM_OK);
                found = id == fid;
            }
            assert_true(found);
            c->checked++;
        }
    }
}

static void the_records_follow_their_particles(void **state)
{
    (void)state;
    const lslam_filter_kind_t kinds[4] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_EXACT, LSLAM_FILTER_FASTSLAM1,
                                          LSLAM_FILTER_FASTSLAM2};
    for (int v = 0; v < 4; v++) {
        lslam3_filter_t *f = new_filter3();
        lslam3_params_t prm;
        ring_params(&prm, kinds[v]);
        prm.known_association = 0;
        prm.n_particles = 12;
        prm.sigma_w_rps[0] = prm.sigma_w_rps[1] = 0.05f;
        prm.resample_ess_frac = 1.0f;
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 21), LSLAM_OK);
        rec_ctx_t c = {0, 0};
        ring_drive(f, 60, 0, records_name_own_landmarks, &c);
        print_message("  kind %d: %d records checked, %d resamplings\n", (int)kinds[v], c.checked, c.resampled);
        assert_true(c.checked > 1000 && c.resampled > 10);
        free(f);
    }
}

/* resampling copies whole particles: after steps that resampled, particles holding one parent's
 * rotation hold its whole state (the used part of x and P, the ids - under unknown association
 * each particle numbers its own landmarks - and the sightings) */
static void resampling_copies_whole_particles(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.n_particles = 30;
    prm.sigma_w_rps[0] = prm.sigma_w_rps[1] = 0.05f;
    prm.resample_ess_frac = 1.0f; /* every step with unequal weights resamples: the last one too */
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 11), LSLAM_OK);
    lslam3_obs_t obs[8];
    const float u[6] = {0.5f, 0.1f, 0.05f, 0, 0, 0};
    for (int k = 0; k < 20; k++) {
        const int64_t t = (int64_t)k * 100000;
        assert_int_equal(lslam3_control(f, t, u), LSLAM_OK);
        assert_int_equal(lslam3_observe(f, t, obs, some_obs(obs, 8, 0), NULL), LSLAM_OK);
    }
    assert_true(lslam3_counters(f)->resamples > 0);
    int pairs = 0;
    for (uint16_t i = 0; i < prm.n_particles; i++) {
        for (uint16_t j = (uint16_t)(i + 1u); j < prm.n_particles; j++) {
            const lslam3_particle_t *a = &f->particle[i], *b = &f->particle[j];
            if (memcmp(a->R, b->R, sizeof(a->R)) != 0) continue;
            pairs++;
            const uint16_t n = (uint16_t)(3u + 3u * a->n_active);
            assert_int_equal(a->n_lm, b->n_lm);
            assert_memory_equal(a->x, b->x, n * sizeof(float));
            for (uint16_t r = 0; r < n; r++) { /* the used part of each packed row */
                const size_t o = packed_index(LSLAM3_DENSE_DIM, r, r);
                assert_memory_equal(&a->P[o], &b->P[o], (size_t)(n - r) * sizeof(float));
            }
            assert_int_equal(a->n_active, b->n_active);
            assert_memory_equal(a->slot_lm, b->slot_lm, a->n_active * sizeof(uint16_t));
            assert_memory_equal(a->lm, b->lm, a->n_lm * sizeof(lslam3_landmark_t));
        }
    }
    print_message("  %d pairs of copies after %u resamplings\n", pairs, lslam3_counters(f)->resamples);
    assert_true(pairs > 2);
    /* the last scan resampled: each particle names the one whose state it now holds, a source
     * kept its own slot, and a copy holds its source's rotation */
    int copied = 0;
    for (uint16_t i = 0; i < prm.n_particles; i++) {
        const uint16_t a = lslam3_particle_parent(f, i);
        assert_true(a < prm.n_particles);
        assert_int_equal(lslam3_particle_parent(f, a), a);
        assert_memory_equal(f->particle[i].R, f->particle[a].R, sizeof(f->particle[i].R));
        copied += a != i;
    }
    assert_true(copied > 0);
    assert_int_equal(lslam3_particle_parent(f, prm.n_particles), LSLAM_NONE);
    assert_int_equal(lslam3_particle_parent(NULL, 0), LSLAM_NONE);
    free(f);
}

/* a copy between particles whose sets differ in size behaves as its source: particle 1 is given
 * the state particle 0 had at an early scan (few landmarks), then at a later scan one is copied
 * over the other by resampling's copy (small over large and large over small). The reference
 * copies the whole particle and fills everything past the source's used part (the dense rows and
 * columns past its dimension, the landmark records and slots past its counts) with NaN and 0xff:
 * the two filters must then go on bit for bit, new landmarks appended where the other held its
 * own - whatever the copy leaves behind is never read, and whatever it must copy it does */
typedef struct {
    int reference;   /* 1: whole copy, poisoned past the used part */
    int small_first; /* 1: the small particle over the large one */
    lslam3_particle_t early;
    float est[200][12];
    uint16_t sizes[2][2]; /* at the copy: n_active, n_lm of dst and src */
} copy_ctx_t;

enum { COPY_EARLY = 8, COPY_AT = 40, COPY_STEPS = 90 };

static void poison_past_used(const lslam3_filter_t *f, lslam3_particle_t *d)
{
    const int dense = f->prm.kind == LSLAM_FILTER_LSLAM || f->prm.kind == LSLAM_FILTER_LSLAM_EXACT;
    const size_t n = dense ? 3u + 3u * d->n_active : 3u;
    for (size_t i = n; i < LSLAM3_DENSE_DIM; i++) d->x[i] = NAN;
    if (dense) {
        for (size_t r = 0; r < LSLAM3_DENSE_DIM; r++) {
            for (size_t c = r; c < LSLAM3_DENSE_DIM; c++) {
                if (c >= n) d->P[packed_index(LSLAM3_DENSE_DIM, r, c)] = NAN;
            }
        }
    } else {
        const size_t used = f->prm.kind == LSLAM_FILTER_FASTSLAM2 ? 36u : 0u;
        for (size_t i = used; i < sizeof(d->P) / sizeof(d->P[0]); i++) d->P[i] = NAN;
    }
    memset(&d->lm[d->n_lm], 0xff, (LSLAM3_MAX_LANDMARKS - d->n_lm) * sizeof(d->lm[0]));
    memset(&d->slot_lm[d->n_active], 0xff, (LSLAM3_MAX_ACTIVE - d->n_active) * sizeof(d->slot_lm[0]));
}

static void copy_after(lslam3_filter_t *f, int k, void *vctx)
{
    copy_ctx_t *c = vctx;
    if (k == COPY_EARLY) c->early = f->particle[0];
    if (k == COPY_AT) {
        f->particle[1] = c->early;
        const uint16_t dst = c->small_first ? 0 : 1, src = c->small_first ? 1 : 0;
        if (f->prm.kind == LSLAM_FILTER_FASTSLAM2) {
            /* the pose Gaussian as a scan without a match leaves it (not drawn): all 36 entries */
            for (int i = 0; i < 36; i++) {
                f->particle[src].P[i] = i % 7 == 0 ? 1e-3f : 1e-5f * (float)(1 + (i / 6) + (i % 6));
            }
        }
        c->sizes[0][0] = f->particle[dst].n_active;
        c->sizes[0][1] = f->particle[dst].n_lm;
        c->sizes[1][0] = f->particle[src].n_active;
        c->sizes[1][1] = f->particle[src].n_lm;
        if (c->reference) {
            f->particle[dst] = f->particle[src];
            poison_past_used(f, &f->particle[dst]);
        } else {
            lslam3_particle_copy(f, dst, src);
        }
    }
    if (k >= COPY_AT && k - COPY_AT < 200) {
        float *e = c->est[k - COPY_AT];
        assert_int_equal(lslam3_estimate(f, e, e + 3), LSLAM_OK);
    }
}

static void copies_between_particles_of_different_sizes(void **state)
{
    (void)state;
    const lslam_filter_kind_t kinds[4] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_EXACT, LSLAM_FILTER_FASTSLAM1,
                                          LSLAM_FILTER_FASTSLAM2};
    copy_ctx_t *c[2];
    for (int i = 0; i < 2; i++) c[i] = calloc(1, sizeof(copy_ctx_t));
    for (int kind = 0; kind < 4; kind++) {
        for (int slots = 0; slots < 2; slots++) {
            if (slots == 1 && kinds[kind] != LSLAM_FILTER_LSLAM) continue;
            for (int small_first = 0; small_first <= 1; small_first++) {
                lslam3_filter_t *f[2];
                for (int r = 0; r < 2; r++) {
                    lslam3_params_t prm;
                    ring_params(&prm, kinds[kind]);
                    prm.n_particles = 2;
                    prm.sigma_w_rps[0] = prm.sigma_w_rps[1] = 0.02f;
                    if (slots) prm.active_slots = 4; /* freezing and re-entry too */
                    f[r] = new_filter3();
                    assert_int_equal(lslam3_init(f[r], &prm, k_p0, k_R0, 17), LSLAM_OK);
                    memset(c[r], 0, sizeof(copy_ctx_t));
                    c[r]->reference = r;
                    c[r]->small_first = small_first;
                    ring_drive(f[r], COPY_STEPS, 0, copy_after, c[r]);
                }
                print_message("  %s%s, %s: dst %u active / %u landmarks, src %u / %u\n", lslam_filter_name(kinds[kind]),
                              slots ? " (4 slots)" : "", small_first ? "small over large" : "large over small",
                              c[0]->sizes[0][0], c[0]->sizes[0][1], c[0]->sizes[1][0], c[0]->sizes[1][1]);
                /* the sizes differ, in the direction named */
                assert_true(c[0]->sizes[small_first ? 1 : 0][1] < c[0]->sizes[small_first ? 0 : 1][1]);
                for (int k = 0; k < COPY_STEPS - COPY_AT; k++) {
                    if (memcmp(c[0]->est[k], c[1]->est[k], sizeof(c[0]->est[k])) != 0) {
                        print_message("  step %d differs: %g %g %g / %g %g %g\n", COPY_AT + k, (double)c[0]->est[k][0],
                                      (double)c[0]->est[k][1], (double)c[0]->est[k][2], (double)c[1]->est[k][0],
                                      (double)c[1]->est[k][1], (double)c[1]->est[k][2]);
                        fail();
                    }
                }
                for (int i = 0; i < 2; i++) {
                    const lslam3_particle_t *a = &f[0]->particle[i], *b = &f[1]->particle[i];
                    assert_int_equal(a->n_lm, b->n_lm);
                    assert_int_equal(a->n_active, b->n_active);
                    assert_memory_equal(a->R, b->R, sizeof(a->R));
                    assert_memory_equal(a->lm, b->lm, a->n_lm * sizeof(a->lm[0]));
                    assert_memory_equal(a->Seta, b->Seta, sizeof(a->Seta));
                    assert_memory_equal(a->Cpe, b->Cpe, sizeof(a->Cpe));
                }
                assert_true(isfinite(c[1]->est[COPY_STEPS - COPY_AT - 1][0]));
                free(f[0]);
                free(f[1]);
            }
        }
    }
    free(c[0]);
    free(c[1]);
}

/* the estimate: the start pose exactly; later the weighted mean of the particles' positions and
 * a rotation (orthonormal) */
static void estimate_is_the_weighted_mean(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.n_particles = 10;
    const float R0[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1}; /* yaw 90 deg */
    assert_int_equal(lslam3_init(f, &prm, k_p0, R0, 5), LSLAM_OK);
    float p[3], R[9];
    assert_int_equal(lslam3_estimate(f, p, R), LSLAM_OK);
    assert_memory_equal(p, k_p0, sizeof(p));
    for (int i = 0; i < 9; i++) assert_float_equal(R[i], R0[i], 1e-6);
    const float u[6] = {1.0f, 0.2f, 0.1f, 0, 0, 0};
    lslam3_obs_t obs[6];
    for (int k = 0; k < 10; k++) {
        assert_int_equal(lslam3_control(f, (int64_t)k * 100000, u), LSLAM_OK);
        assert_int_equal(lslam3_observe(f, (int64_t)k * 100000, obs, some_obs(obs, 6, 0), NULL), LSLAM_OK);
    }
    double ws = 0, m[3] = {0, 0, 0};
    for (uint16_t i = 0; i < prm.n_particles; i++) {
        const double w = exp((double)lslam3_log_weight(f, i));
        float q[3];
        lslam3_particle_pose(f, i, q, NULL, NULL);
        ws += w;
        for (int c = 0; c < 3; c++) m[c] += w * q[c];
    }
    assert_int_equal(lslam3_estimate(f, p, R), LSLAM_OK);
    for (int c = 0; c < 3; c++) assert_float_equal(p[c], m[c] / ws, 1e-5);
    /* the position's covariance: the weighted mixture of the particles' covariances and their
     * spread about that mean, in double here; every kind (FastSLAM's particles carry none of their
     * own: the spread alone) */
    for (int kind = 0; kind < 4; kind++) {
        static const lslam_filter_kind_t kinds[4] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_EXACT,
                                                     LSLAM_FILTER_FASTSLAM1, LSLAM_FILTER_FASTSLAM2};
        lslam3_params_t q;
        lslam3_params_default(&q);
        q.kind = kinds[kind];
        q.n_particles = 10;
        assert_int_equal(lslam3_init(f, &q, k_p0, R0, 11), LSLAM_OK);
        float P[6];
        assert_int_equal(lslam3_position_cov(f, P), LSLAM_OK); /* at the start: the start's (none) */
        for (int c = 0; c < 6; c++) assert_float_equal(P[c], 0.0f, 0.0f);
        for (int k = 0; k < 10; k++) {
            assert_int_equal(lslam3_control(f, (int64_t)k * 100000, u), LSLAM_OK);
            assert_int_equal(lslam3_observe(f, (int64_t)k * 100000, obs, some_obs(obs, 6, 0), NULL), LSLAM_OK);
        }
        f->pf.logw[3] = -0.8f; /* unequal weights, as between resamplings */
        f->pf.logw[7] = -2.5f;
        float pm[3];
        assert_int_equal(lslam3_estimate(f, pm, NULL), LSLAM_OK);
        double S[6] = {0, 0, 0, 0, 0, 0}, W = 0;
        for (uint16_t i = 0; i < q.n_particles; i++) {
            const double w = exp((double)lslam3_log_weight(f, i));
            float x[3], Pi[6];
            lslam3_particle_pose(f, i, x, Pi, NULL);
            const double d[3] = {(double)x[0] - pm[0], (double)x[1] - pm[1], (double)x[2] - pm[2]};
            int e = 0;
            for (int r = 0; r < 3; r++)
                for (int c = r; c < 3; c++, e++) S[e] += w * ((double)Pi[e] + d[r] * d[c]);
            W += w;
        }
        assert_int_equal(lslam3_position_cov(f, P), LSLAM_OK);
        double big = 0;
        for (int e = 0; e < 6; e++) big = fmax(big, fabs(S[e] / W));
        assert_true(big > 0.0);
        for (int e = 0; e < 6; e++) assert_float_equal(P[e], S[e] / W, 1e-5 * big);
        assert_int_equal(lslam3_position_cov(NULL, P), LSLAM_ERR_ARG);
        assert_int_equal(lslam3_position_cov(f, NULL), LSLAM_ERR_ARG);
    }
    lslam3_filter_t *blank = new_filter3(); /* never initialised */
    float Pb[6];
    assert_int_equal(lslam3_position_cov(blank, Pb), LSLAM_ERR_STATE);
    free(blank);
    assert_int_equal(lslam3_init(f, &prm, k_p0, R0, 5), LSLAM_OK);
    /* R orthonormal */
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            double d = 0;
            for (int c = 0; c < 3; c++) d += (double)R[3 * c + a] * R[3 * c + b];
            assert_float_equal(d, a == b ? 1.0 : 0.0, 1e-5);
        }
    assert_int_equal(lslam3_estimate(NULL, p, R), LSLAM_ERR_ARG);
    /* the rotation is the weighted chordal mean: for rotations about one axis by angles t_i with
     * weights w_i, the rotation by atan2(sum w sin t, sum w cos t) - set on the particles here */
    const float t[3] = {0.9f, -0.3f, 1.4f};
    const float lw[3] = {0.0f, -0.7f, -1.5f};
    prm.n_particles = 3;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 5), LSLAM_OK);
    double sc = 0, ss = 0;
    for (int i = 0; i < 3; i++) {
        /* about the axis (1, 2, 2) / 3 */
        const double ax[3] = {1.0 / 3, 2.0 / 3, 2.0 / 3}, c = cos(t[i]), sn = sin(t[i]);
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) {
                const double K = a == b ? 0.0 : ((a == 0 && b == 1) ? -ax[2] : (a == 1 && b == 0) ? ax[2]
                                 : (a == 0 && b == 2) ? ax[1] : (a == 2 && b == 0) ? -ax[1]
                                 : (a == 1 && b == 2) ? -ax[0] : ax[0]);
                f->particle[i].R[3 * a + b] = (float)((a == b ? c : 0.0) + (1 - c) * ax[a] * ax[b] + sn * K);
            }
        f->pf.logw[i] = lw[i];
        sc += exp(lw[i]) * cos(t[i]);
        ss += exp(lw[i]) * sin(t[i]);
    }
    assert_int_equal(lslam3_estimate(f, NULL, R), LSLAM_OK);
    const double want = atan2(ss, sc);
    /* the angle of R about the axis: trace = 1 + 2 cos, and the sign from the skew part */
    const double ang = atan2(0.5 * ((R[7] - R[5]) / 3.0 + 2 * (R[2] - R[6]) / 3.0 + 2 * (R[3] - R[1]) / 3.0),
                             0.5 * ((double)R[0] + R[4] + R[8] - 1.0));
    print_message("  chordal mean: %.5f rad, closed form %.5f rad\n", ang, want);
    assert_float_equal(ang, want, 1e-4);
    free(f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(params_check_names_the_field),
        cmocka_unit_test(bad_inputs_change_nothing),
        cmocka_unit_test(a_scan_repairs_rounding_and_faults_non_finite),
        cmocka_unit_test(matches_are_counted_as_in_the_planar_filter),
        cmocka_unit_test(the_step_report_says_what_went_wrong),
        cmocka_unit_test(a_full_landmark_table_is_counted),
        cmocka_unit_test(known_ids_stay_the_datas),
        cmocka_unit_test(the_scans_association_is_recorded),
        cmocka_unit_test(the_records_follow_their_particles),
        cmocka_unit_test(resampling_copies_whole_particles),
        cmocka_unit_test(copies_between_particles_of_different_sizes),
        cmocka_unit_test(estimate_is_the_weighted_mean),
    };
    return cmocka_run_group_tests_name("filter3", tests, NULL, NULL);
}
