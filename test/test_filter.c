/* Public API contract: parameter checks, input checks that leave the state untouched, time
 * handling, counters, read-out functions, and a short run of every variant. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "helpers.h"
#include "internal.h"

static int setup(void **state)
{
    *state = new_filter();
    return *state == NULL;
}

static int teardown(void **state)
{
    free(*state);
    return 0;
}

static const lslam_pose_t k_start = {0.0f, 0.0f, 0.0f};

/* lslam_params_check names the parameter, its value and its range */
static void a_refused_parameter_is_named(void **state)
{
    (void)state;
    lslam_params_t p;
    lslam_param_error_t why;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 4);
    assert_int_equal(lslam_params_check(&p, &why), LSLAM_OK);
    assert_null(why.field);
    p.vehicle.L_m = 0.05f;
    assert_int_equal(lslam_params_check(&p, &why), LSLAM_ERR_CONFIG);
    assert_string_equal(why.field, "vehicle.L_m");
    assert_float_equal(why.value, 0.05f, 0.0f);
    assert_float_equal(why.min, 0.1f, 0.0f);
    assert_int_equal(why.min_open, 1);
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 4);
    p.new_chi2 = p.gate_chi2 - 1.0f;
    assert_int_equal(lslam_params_check(&p, &why), LSLAM_ERR_CONFIG);
    assert_string_equal(why.field, "new_chi2");
    assert_float_equal(why.min, p.gate_chi2, 0.0f);
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 4);
    p.vehicle.H_m = 3.9f;
    assert_int_equal(lslam_params_check(&p, &why), LSLAM_ERR_CONFIG);
    assert_string_equal(why.field, "vehicle.H_m");
    assert_non_null(why.note);
    assert_true(why.max > 0.0f && why.max < 3.9f && why.max_open == 1);
    p.vehicle.H_m = 0.99f * why.max; /* just inside the bound it states */
    assert_int_equal(lslam_params_check(&p, &why), LSLAM_OK);
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 4);
    p.n_particles = LSLAM_MAX_PARTICLES + 1;
    assert_int_equal(lslam_params_check(&p, &why), LSLAM_ERR_CONFIG);
    assert_string_equal(why.field, "n_particles");
    assert_float_equal(why.max, (float)LSLAM_MAX_PARTICLES, 0.0f);
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 4);
    p.sigma_bearing_rad = NAN;
    assert_int_equal(lslam_params_check(&p, &why), LSLAM_ERR_CONFIG);
    assert_string_equal(why.field, "sigma_bearing_rad");
    assert_int_equal(lslam_params_check(NULL, &why), LSLAM_ERR_ARG);
    assert_int_equal(lslam_params_check(&p, NULL), LSLAM_ERR_CONFIG);
}

static void bad_parameters_are_refused(void **state)
{
    lslam_filter_t *f = *state;
    lslam_params_t p;
#define EXPECT_CONFIG(stmt)                                                                       \
    do {                                                                                          \
        bicycle_params(&p, LSLAM_FILTER_LSLAM, 4);                                                \
        stmt;                                                                                     \
        assert_int_equal(lslam_init(f, &p, &k_start, 1), LSLAM_ERR_CONFIG);                       \
    } while (0)
    EXPECT_CONFIG(p.n_particles = 0);
    EXPECT_CONFIG(p.n_particles = LSLAM_MAX_PARTICLES + 1);
    EXPECT_CONFIG(p.kind = (lslam_filter_kind_t)9);
    EXPECT_CONFIG(p.vehicle.L_m = 0.0f);
    EXPECT_CONFIG(p.vehicle.L_m = NAN);
    EXPECT_CONFIG(p.vehicle.H_m = 3.9f); /* 1 - tan(s) H / L reaches zero inside the steering range */
    EXPECT_CONFIG(p.sigma_v_mps = -1.0f);
    EXPECT_CONFIG(p.sigma_steer_rad = INFINITY);
    EXPECT_CONFIG(p.sigma_range_m = 0.0f);
    EXPECT_CONFIG(p.sigma_bearing_rad = NAN);
    EXPECT_CONFIG(p.max_range_m = 0.0f);
    EXPECT_CONFIG(p.fov_rad = 7.0f);
    EXPECT_CONFIG(p.gate_chi2 = 0.0f);
    EXPECT_CONFIG(p.new_chi2 = p.gate_chi2 - 1.0f);
    EXPECT_CONFIG(p.search_radius_m = 0.0f);
    EXPECT_CONFIG(p.promote_hits = 0);
    EXPECT_CONFIG(p.resample_ess_frac = 1.5f);
    EXPECT_CONFIG(p.active_slots = 0);
    EXPECT_CONFIG(p.active_slots = LSLAM_MAX_ACTIVE + 1);
    EXPECT_CONFIG(p.active_window = 0);
    EXPECT_CONFIG(p.ci_w_min = 0.0f);
    EXPECT_CONFIG(p.ci_w_max = 1.0f);
    EXPECT_CONFIG(p.max_speed_mps = 0.0f);
    EXPECT_CONFIG(p.max_steer_rad = 1.3f);
    EXPECT_CONFIG(p.max_obs_range_m = NAN);
    EXPECT_CONFIG(p.min_obs_range_m = -1.0f);
    EXPECT_CONFIG(p.min_obs_range_m = 2000.0f); /* beyond max_obs_range_m */
    EXPECT_CONFIG(p.max_gap_ms = 0);
#undef EXPECT_CONFIG
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 4);
    assert_int_equal(lslam_init(NULL, &p, &k_start, 1), LSLAM_ERR_ARG);
    assert_int_equal(lslam_init(f, NULL, &k_start, 1), LSLAM_ERR_ARG);
    const lslam_pose_t nan_pose = {NAN, 0.0f, 0.0f};
    assert_int_equal(lslam_init(f, &p, &nan_pose, 1), LSLAM_ERR_NUMERIC);
    const lslam_pose_t nan_y = {0.0f, NAN, 0.0f}, inf_phi = {0.0f, 0.0f, INFINITY};
    assert_int_equal(lslam_init(f, &p, &nan_y, 1), LSLAM_ERR_NUMERIC);
    assert_int_equal(lslam_init(f, &p, &inf_phi, 1), LSLAM_ERR_NUMERIC);
    /* a caller of other capacities (test_build has the whole case): the key, and the size, each */
    assert_int_equal(lslam_build_key(), LSLAM_BUILD_KEY);
    assert_int_equal(lslam_init_build(f, &p, &k_start, 1, LSLAM_BUILD_KEY ^ 1u, sizeof(*f)), LSLAM_ERR_BUILD);
    assert_int_equal(lslam_init_build(f, &p, &k_start, 1, LSLAM_BUILD_KEY, sizeof(*f) - 8u), LSLAM_ERR_BUILD);
    assert_int_equal(lslam_init(f, &p, &k_start, 1), LSLAM_OK);
}

static void uninitialised_filter_is_refused(void **state)
{
    lslam_filter_t *f = *state;
    memset(f, 0, sizeof(*f));
    lslam_pose_t e;
    assert_int_equal(lslam_control(f, 0, 1.0f, 0.0f), LSLAM_ERR_STATE);
    assert_int_equal(lslam_observe(f, 0, NULL, 0, NULL), LSLAM_ERR_STATE);
    assert_int_equal(lslam_estimate(f, &e, NULL), LSLAM_ERR_STATE);
    assert_int_equal(lslam_control(NULL, 0, 1.0f, 0.0f), LSLAM_ERR_ARG);
}

/* a control or scan refused for a bad value changes nothing: the next good input gives exactly
 * the same result as if the bad one had never been sent */
/* every byte of the state but the counters is as before the call */
static void assert_unchanged(const lslam_filter_t *g, const lslam_filter_t *snap)
{
    const size_t a = offsetof(lslam_filter_t, cnt);
    const size_t b = a + sizeof(lslam_counters_t);
    assert_memory_equal(g, snap, a);
    assert_memory_equal((const char *)g + b, (const char *)snap + b, sizeof(*g) - b);
}

static void bad_inputs_change_nothing(void **state)
{
    lslam_filter_t *f = *state;
    lslam_filter_t *ref = new_filter();
    lslam_filter_t *snap = new_filter();
    assert_non_null(ref);
    assert_non_null(snap);
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 8);
    p.fov_rad = 3.14159265f; /* 180 deg ahead */
    p.max_speed_mps = 20.0f;
    p.max_steer_rad = 0.8f;
    p.max_obs_range_m = 100.0f;
    for (int pass = 0; pass < 2; pass++) {
        lslam_filter_t *g = pass ? ref : f;
        assert_int_equal(lslam_init(g, &p, &k_start, 11), LSLAM_OK);
        assert_int_equal(lslam_control(g, 0, 2.0f, 0.1f), LSLAM_OK);
        const lslam_obs_t good[2] = {{10.0f, 0.1f, LSLAM_ID_UNKNOWN}, {7.0f, -0.4f, LSLAM_ID_UNKNOWN}};
        assert_int_equal(lslam_observe(g, 20000, good, 2, NULL), LSLAM_OK); /* a map to lose */
        if (pass == 0) {
            memcpy(snap, g, sizeof(*g));
#define REFUSED(call, want)                                                                       \
    do {                                                                                          \
        assert_int_equal(call, want);                                                             \
        assert_unchanged(g, snap);                                                                \
    } while (0)
            REFUSED(lslam_control(g, 50000, NAN, 0.0f), LSLAM_ERR_NUMERIC);
            REFUSED(lslam_control(g, 50000, 1.0f, INFINITY), LSLAM_ERR_NUMERIC);
            REFUSED(lslam_control(g, 50000, 1e30f, 0.0f), LSLAM_ERR_LIMIT); /* the speed of a rocket */
            REFUSED(lslam_control(g, 50000, -20.5f, 0.0f), LSLAM_ERR_LIMIT);
            REFUSED(lslam_control(g, 50000, 1.0f, 0.81f), LSLAM_ERR_LIMIT);
            REFUSED(lslam_control(g, 50000, 1.0f, 1.3f), LSLAM_ERR_LIMIT);
            REFUSED(lslam_control_aided(g, 50000, 1.0f, 0.0f, NAN), LSLAM_ERR_NUMERIC);
            REFUSED(lslam_control(g, 10000, 1.0f, 0.0f), LSLAM_ERR_TIME);
            const lslam_obs_t bad[3] = {{10.0f, 0.1f, LSLAM_ID_UNKNOWN}, {-1.0f, 0.0f, LSLAM_ID_UNKNOWN},
                                        {5.0f, 0.0f, LSLAM_ID_UNKNOWN}};
            REFUSED(lslam_observe(g, 50000, bad, 3, NULL), LSLAM_ERR_NUMERIC);
            const lslam_obs_t zero = {0.0f, 0.0f, LSLAM_ID_UNKNOWN};
            REFUSED(lslam_observe(g, 50000, &zero, 1, NULL), LSLAM_ERR_NUMERIC);
            const lslam_obs_t badb = {10.0f, 4.0f, LSLAM_ID_UNKNOWN};
            REFUSED(lslam_observe(g, 50000, &badb, 1, NULL), LSLAM_ERR_NUMERIC);
            const lslam_obs_t nanr = {NAN, 0.0f, LSLAM_ID_UNKNOWN};
            REFUSED(lslam_observe(g, 50000, &nanr, 1, NULL), LSLAM_ERR_NUMERIC);
            const lslam_obs_t infb = {5.0f, INFINITY, LSLAM_ID_UNKNOWN};
            REFUSED(lslam_observe(g, 50000, &infb, 1, NULL), LSLAM_ERR_NUMERIC);
            const lslam_obs_t far = {150.0f, 0.0f, LSLAM_ID_UNKNOWN};
            REFUSED(lslam_observe(g, 50000, &far, 1, NULL), LSLAM_ERR_LIMIT);
            const lslam_obs_t near = {1e-3f, 0.0f, LSLAM_ID_UNKNOWN}; /* inside the sensor */
            REFUSED(lslam_observe(g, 50000, &near, 1, NULL), LSLAM_ERR_LIMIT);
            const lslam_obs_t behind = {10.0f, 2.5f, LSLAM_ID_UNKNOWN}; /* behind a 180 deg laser */
            REFUSED(lslam_observe(g, 50000, &behind, 1, NULL), LSLAM_ERR_LIMIT);
            lslam_obs_t many[LSLAM_MAX_OBS + 1];
            for (int i = 0; i <= LSLAM_MAX_OBS; i++) many[i] = (lslam_obs_t){5.0f, 0.0f, LSLAM_ID_UNKNOWN};
            REFUSED(lslam_observe(g, 50000, many, LSLAM_MAX_OBS + 1, NULL), LSLAM_ERR_CAPACITY);
            REFUSED(lslam_observe(g, 10000, good, 2, NULL), LSLAM_ERR_TIME);
            REFUSED(lslam_observe(g, 50000, NULL, 2, NULL), LSLAM_ERR_ARG);
#undef REFUSED
            assert_int_equal(g->cnt.rejected_inputs, 18);
            assert_int_equal(g->cnt.out_of_limits, 7);
        }
        assert_int_equal(lslam_observe(g, 100000, good, 2, NULL), LSLAM_OK);
        assert_int_equal(lslam_control(g, 125000, 2.0f, 0.1f), LSLAM_OK);
        /* a bearing outside the field of view by less than 5 sigma of its noise is a sensor's */
        const lslam_obs_t edge = {8.0f, 1.5708f + 0.05f, LSLAM_ID_UNKNOWN};
        assert_int_equal(lslam_observe(g, 150000, &edge, 1, NULL), LSLAM_OK);
    }
    lslam_pose_t a, b;
    float ca[3], cb[3];
    lslam_estimate(f, &a, ca);
    lslam_estimate(ref, &b, cb);
    assert_true(a.x_m == b.x_m && a.y_m == b.y_m && a.phi_rad == b.phi_rad && ca[0] == cb[0]);
    assert_int_equal(lslam_landmark_count(f, 0), lslam_landmark_count(ref, 0));
    free(ref);
    free(snap);
}

/* a jump of the clock by hours, and a repeated time: accepted; the motion over the gap is the
 * held control's over max_gap_ms only, counted; the state stays finite and keeps its map */
static void a_time_jump_is_a_gap_not_a_flight(void **state)
{
    lslam_filter_t *f = *state;
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 8);
    assert_int_equal(lslam_init(f, &p, &k_start, 2), LSLAM_OK);
    assert_int_equal(lslam_control(f, 0, 5.0f, 0.0f), LSLAM_OK);
    const lslam_obs_t o = {10.0f, 0.1f, LSLAM_ID_UNKNOWN};
    assert_int_equal(lslam_observe(f, 100000, &o, 1, NULL), LSLAM_OK);
    assert_int_equal(lslam_observe(f, 100000, &o, 1, NULL), LSLAM_OK); /* the same time again: a split scan */
    const uint16_t nl = lslam_landmark_count(f, 0);
    lslam_pose_t before;
    assert_int_equal(lslam_estimate(f, &before, NULL), LSLAM_OK);
    const int64_t hours = 3LL * 3600 * 1000000;
    assert_int_equal(lslam_control(f, hours, 0.0f, 0.0f), LSLAM_OK);
    assert_int_equal(f->cnt.time_gaps, 1);
    lslam_pose_t after;
    float cov[3];
    assert_int_equal(lslam_estimate(f, &after, cov), LSLAM_OK);
    /* 5 m/s for 1 s (max_gap_ms), not for three hours (54 km) */
    assert_true(fabsf(after.x_m - before.x_m) < 5.0f * 1.0f + 0.5f && after.x_m - before.x_m > 4.0f);
    assert_true(isfinite(cov[0]) && isfinite(cov[2]));
    assert_int_equal(lslam_landmark_count(f, 0), nl);
    assert_int_equal(lslam_observe(f, hours + 100000, &o, 1, NULL), LSLAM_OK);
    assert_int_equal(f->cnt.time_gaps, 1); /* stopped: no motion to cap */
    assert_int_equal(f->cnt.rejected_inputs, 0);
}

/* the step report's fault bits: each set exactly in the step whose counter grew */
static void step_bits_match(const lslam_counters_t *c0, const lslam_counters_t *c, uint8_t faults)
{
    assert_int_equal((faults & LSLAM_STEP_NUMERIC_FAULT) != 0, c->numeric_faults != c0->numeric_faults);
    assert_int_equal((faults & LSLAM_STEP_WEIGHT_RESET) != 0, c->weight_resets != c0->weight_resets);
    assert_int_equal((faults & LSLAM_STEP_POOL_FULL) != 0, c->pool_full != c0->pool_full);
    assert_int_equal((faults & LSLAM_STEP_DENSE_FULL) != 0, c->dense_full != c0->dense_full);
    assert_int_equal((faults & LSLAM_STEP_CAPPED) != 0, c->capped != c0->capped);
    assert_int_equal((faults & LSLAM_STEP_PSD_REPAIR) != 0, c->psd_repairs != c0->psd_repairs);
    assert_int_equal((faults & LSLAM_STEP_TIME_GAP) != 0, c->time_gaps != c0->time_gaps);
    assert_int_equal((faults & LSLAM_STEP_OUT_OF_RANGE) != 0, c->out_of_range != c0->out_of_range);
}

static uint8_t observe_bits(lslam_filter_t *f, int64_t t, const lslam_obs_t *o, uint16_t n)
{
    const lslam_counters_t c0 = f->cnt;
    lslam_step_report_t rep;
    rep.faults = 0xffu;
    assert_int_equal(lslam_observe(f, t, o, n, &rep), LSLAM_OK);
    step_bits_match(&c0, &f->cnt, rep.faults);
    return (uint8_t)(rep.faults & ~LSLAM_STEP_PSD_REPAIR); /* rounding repairs come and go */
}

static void the_step_report_says_what_went_wrong(void **state)
{
    lslam_filter_t *f = *state;
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 8);
    p.max_updates = 1;
    p.max_range_m = 30.0f;
    assert_int_equal(lslam_init(f, &p, &k_start, 2), LSLAM_OK);
    assert_int_equal(lslam_control(f, 0, 1.0f, 0.0f), LSLAM_OK);
    const double pose[3] = {0, 0, 0};
    lslam_obs_t o[3] = {obs_of(pose, 10.0, 5.0, LSLAM_ID_UNKNOWN), obs_of(pose, 12.0, -6.0, LSLAM_ID_UNKNOWN),
                        obs_of(pose, 8.0, 1.0, LSLAM_ID_UNKNOWN)};
    assert_int_equal(observe_bits(f, 0, o, 3), 0);                  /* three new landmarks */
    assert_int_equal(observe_bits(f, 0, o, 3), LSLAM_STEP_CAPPED);  /* three matches, one used */
    const lslam_obs_t far = {40.0f, 0.1f, LSLAM_ID_UNKNOWN};
    assert_int_equal(observe_bits(f, 10000, &far, 1), LSLAM_STEP_OUT_OF_RANGE);
    assert_int_equal(observe_bits(f, 5000000, &far, 1), LSLAM_STEP_TIME_GAP | LSLAM_STEP_OUT_OF_RANGE); /* 5 s */
    assert_int_equal(observe_bits(f, 5000000, NULL, 0), 0);
    /* every particle faulted: the weight reset and the numeric faults */
    for (uint16_t i = 0; i < p.n_particles; i++) {
        f->particle[i].x[0] = NAN;
    }
    assert_int_equal(observe_bits(f, 5100000, o, 3) & (LSLAM_STEP_NUMERIC_FAULT | LSLAM_STEP_WEIGHT_RESET),
                     LSLAM_STEP_NUMERIC_FAULT | LSLAM_STEP_WEIGHT_RESET);
}

/* FastSLAM 1.0 draws each particle's steering: driving straight (measured steering 0), the
 * particles' headings spread with the variance steps (dt v / L)^2 sigma_steer^2 (the car's
 * heading rate v tan(s) / L to first order) - within the sampling bounds of 100 particles */
static void fastslam1_headings_spread_with_the_steering_noise(void **state)
{
    lslam_filter_t *f = *state;
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_FASTSLAM1, 100);
    p.slip_m2ps = 0.0f;
    assert_int_equal(lslam_init(f, &p, &k_start, 7), LSLAM_OK);
    const int steps = 20;
    const double dt = 0.1, v = 5.0;
    for (int k = 0; k <= steps; k++) {
        assert_int_equal(lslam_control(f, (int64_t)k * 100000, (float)v, 0.0f), LSLAM_OK);
    }
    double m = 0, q = 0;
    for (uint16_t i = 0; i < p.n_particles; i++) {
        lslam_pose_t pose;
        assert_int_equal(lslam_particle_pose(f, i, &pose), LSLAM_OK);
        m += pose.phi_rad;
        q += (double)pose.phi_rad * pose.phi_rad;
    }
    m /= p.n_particles;
    const double var = q / p.n_particles - m * m;
    const double want = steps * (dt * v / 4.0) * (dt * v / 4.0) * (double)p.sigma_steer_rad * p.sigma_steer_rad;
    print_message("  heading variance %.3g, the model's %.3g\n", var, want);
    assert_true(var > 0.5 * want && var < 1.6 * want);
}

/* every weight underflowing (every particle faulted): the weights are reset, counted, the filter
 * goes on */
static void every_weight_underflowing_resets_them(void **state)
{
    lslam_filter_t *f = *state;
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_FASTSLAM1, 4);
    assert_int_equal(lslam_init(f, &p, &k_start, 2), LSLAM_OK);
    for (uint16_t i = 0; i < 4; i++) f->pf.logw[i] = -INFINITY;
    lslam_step_report_t rep;
    assert_int_equal(lslam_observe(f, 0, NULL, 0, &rep), LSLAM_OK);
    assert_int_equal(f->cnt.weight_resets, 1);
    for (uint16_t i = 0; i < 4; i++) assert_true(f->pf.logw[i] == 0.0f);
    assert_float_equal(rep.ess, 4.0f, 1e-6);
    lslam_pose_t e;
    assert_int_equal(lslam_estimate(f, &e, NULL), LSLAM_OK);
}

static void time_going_backwards_is_refused(void **state)
{
    lslam_filter_t *f = *state;
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_FASTSLAM1, 4);
    assert_int_equal(lslam_init(f, &p, &k_start, 1), LSLAM_OK);
    assert_int_equal(lslam_control(f, 1000000, 1.0f, 0.0f), LSLAM_OK);
    assert_int_equal(lslam_control(f, 999999, 1.0f, 0.0f), LSLAM_ERR_TIME);
    assert_int_equal(lslam_observe(f, 999999, NULL, 0, NULL), LSLAM_ERR_TIME);
    assert_int_equal(lslam_control(f, 1000000, 1.0f, 0.0f), LSLAM_OK); /* equal time is fine */
    assert_int_equal(f->cnt.rejected_inputs, 2);
    assert_int_equal(f->t_us, 1000000);
}

/* every variant on the same short drive with exact observations of three landmarks stays near
 * the truth and maps them, with no numeric faults */
static void every_variant_runs(void **state)
{
    lslam_filter_t *f = *state;
    const double lm[3][2] = {{10.0, 5.0}, {15.0, -6.0}, {25.0, 3.0}};
    for (int k = 0; k < LSLAM_FILTER_COUNT; k++) {
        lslam_params_t p;
        bicycle_params(&p, (lslam_filter_kind_t)k, 10);
        assert_int_equal(lslam_init(f, &p, &k_start, 3), LSLAM_OK);
        double pose[3] = {0, 0, 0};
        for (int step = 0; step <= 100; step++) {
            const int64_t t = (int64_t)step * 50000;
            assert_int_equal(lslam_control(f, t, 2.0f, 0.0f), LSLAM_OK);
            if (step % 4 == 0) {
                lslam_obs_t o[3];
                for (int j = 0; j < 3; j++) o[j] = obs_of(pose, lm[j][0], lm[j][1], LSLAM_ID_UNKNOWN);
                lslam_step_report_t rep;
                assert_int_equal(lslam_observe(f, t, o, 3, &rep), LSLAM_OK);
                assert_int_equal(rep.n_obs, 3);
                assert_true(rep.ess > 0.0f && rep.ess <= 10.001f);
            }
            pose[0] += 0.1;
        }
        lslam_pose_t e;
        float cov[3];
        assert_int_equal(lslam_estimate(f, &e, cov), LSLAM_OK);
        assert_true(fabs(e.x_m - 10.0) < 0.5 && fabs(e.y_m) < 0.5); /* truth (10, 0) after 5 s */
        assert_true(cov[0] >= 0.0f && cov[2] >= 0.0f);
        const uint16_t best = lslam_best_particle(f);
        assert_int_equal(lslam_landmark_count(f, best), 3);
        for (uint16_t i = 0; i < 3; i++) {
            lslam_landmark_est_t le;
            assert_int_equal(lslam_landmark_get(f, best, i, &le), LSLAM_OK);
            double dmin = 1e9;
            for (int j = 0; j < 3; j++) dmin = fmin(dmin, hypot(le.m[0] - lm[j][0], le.m[1] - lm[j][1]));
            assert_true(dmin < 0.5);
            assert_true(le.P[0] > 0.0f && le.P[2] > 0.0f && le.P[0] * le.P[2] > le.P[1] * le.P[1]);
        }
        assert_int_equal(lslam_landmark_get(f, best, 3, &(lslam_landmark_est_t){0}), LSLAM_ERR_ARG);
        assert_int_equal(f->cnt.numeric_faults, 0);
        assert_int_equal(f->cnt.scans, 26);
        assert_int_equal(f->cnt.new_landmarks, 30); /* each particle starts each landmark once */
    }
}

/* a copy between particles whose sets differ in size behaves as its source (as test_filter3's):
 * particle 1 is given what particle 0 held at an early scan, then at a later scan one is copied
 * over the other by resampling's copy, small over large and large over small. The reference
 * copies the whole particle and fills everything past the source's used part (dense rows and
 * columns, landmark records, slots, tentative list, lslam-paper's records) with NaN and 0xff:
 * the two filters must go on bit for bit */
enum { PC_EARLY = 3, PC_AT = 33, PC_SCANS = 60 };

static void planar_poison_past_used(const lslam_filter_t *f, lslam_particle_t *d)
{
    const size_t n = 2u + 2u * d->n_active, st = f->dense_stride;
    for (size_t i = n; i < LSLAM_DENSE_DIM; i++) d->x[i] = NAN;
    for (size_t r = 0; r < st; r++) {
        for (size_t c = r; c < st; c++) {
            if (c >= n) d->P[packed_index(st, r, c)] = NAN;
        }
    }
    memset(&d->lm[d->n_lm], 0xff, (LSLAM_MAX_LANDMARKS - d->n_lm) * sizeof(d->lm[0]));
    memset(&d->slot_lm[d->n_active], 0xff, (LSLAM_MAX_ACTIVE - d->n_active) * sizeof(d->slot_lm[0]));
    memset(&d->tent[d->n_tent], 0xff, (LSLAM_MAX_TENTATIVE - d->n_tent) * sizeof(d->tent[0]));
#if LSLAM_WITH_PAPER
    memset(&d->plm[d->n_lm], 0xff, (LSLAM_MAX_LANDMARKS - d->n_lm) * sizeof(d->plm[0]));
#endif
}

/* a lane of posts every 4 m on both sides; 2 m/s, a scan every 0.2 s, range 12 m */
static void lane_drive(lslam_filter_t *f, int reference, int small_first, float est[PC_SCANS][3], uint16_t sz[6])
{
    static lslam_particle_t early;
    double pose[3] = {0.0, 0.0, 0.0};
    for (int s = 0; s < PC_SCANS; s++) {
        for (int c = 0; c < 4; c++) {
            const int64_t t = ((int64_t)s * 4 + c) * 50000;
            assert_int_equal(lslam_control(f, t, 2.0f, 0.01f * sinf(0.3f * (float)s)), LSLAM_OK);
            pose[0] += 0.1;
        }
        lslam_obs_t o[LSLAM_MAX_OBS];
        uint16_t n = 0;
        for (int j = 0; j < 40 && n < LSLAM_MAX_OBS; j++) {
            const double lx = 4.0 * (j / 2), ly = j % 2 ? 5.0 : -5.0;
            if (hypot(lx - pose[0], ly - pose[1]) > 12.0) continue;
            o[n] = obs_of(pose, lx, ly, f->prm.known_association ? (uint32_t)j : LSLAM_ID_UNKNOWN);
            o[n].range_m += 0.05f * sinf((float)(7 * s + 3 * j)); /* uneven errors: unequal weights */
            n++;
        }
        assert_int_equal(lslam_observe(f, ((int64_t)s * 4 + 4) * 50000, o, n, NULL), LSLAM_OK);
        if (s == PC_EARLY) early = f->particle[0];
        if (s == PC_AT) {
            f->particle[1] = early;
            const uint16_t dst = small_first ? 0 : 1, src = small_first ? 1 : 0;
            sz[0] = f->particle[dst].n_active;
            sz[1] = f->particle[dst].n_lm;
            sz[2] = f->particle[dst].n_tent;
            sz[3] = f->particle[src].n_active;
            sz[4] = f->particle[src].n_lm;
            sz[5] = f->particle[src].n_tent;
            if (reference) {
                f->particle[dst] = f->particle[src];
                memcpy(f->obs_lm[dst], f->obs_lm[src], sizeof(f->obs_lm[0][0]) * f->n_last_obs);
                planar_poison_past_used(f, &f->particle[dst]);
            } else {
                lslam_particle_copy(f, dst, src);
            }
        }
        lslam_pose_t e;
        float cov[3];
        assert_int_equal(lslam_estimate(f, &e, cov), LSLAM_OK);
        est[s][0] = e.x_m;
        est[s][1] = e.y_m;
        est[s][2] = e.phi_rad;
    }
}

static void copies_between_particles_of_different_sizes(void **state)
{
    (void)state;
    for (int k = 0; k < LSLAM_FILTER_COUNT; k++) {
        for (int mode = 0; mode < 3; mode++) { /* known; unknown; unknown with tentatives and 3 slots */
            for (int small_first = 0; small_first <= 1; small_first++) {
                lslam_filter_t *f[2];
                float est[2][PC_SCANS][3];
                uint16_t sz[2][6];
                for (int r = 0; r < 2; r++) {
                    lslam_params_t p;
                    bicycle_params(&p, (lslam_filter_kind_t)k, 2);
                    p.max_range_m = 12.5f;
                    p.known_association = mode == 0;
                    if (mode == 2) {
                        p.promote_hits = 3;
                        p.delete_misses = 5;
                        if (k == LSLAM_FILTER_LSLAM) p.active_slots = 3;
                    }
                    f[r] = new_filter();
                    assert_int_equal(lslam_init(f[r], &p, &k_start, 23), LSLAM_OK);
                    lane_drive(f[r], r, small_first, est[r], sz[r]);
                }
                print_message("  %s, %s, %s: dst %u active / %u landmarks / %u tentative, src %u / %u / %u\n",
                              lslam_filter_name((lslam_filter_kind_t)k), mode == 0 ? "known" : mode == 1 ? "unknown" : "tentative",
                              small_first ? "small over large" : "large over small", sz[0][0], sz[0][1], sz[0][2], sz[0][3],
                              sz[0][4], sz[0][5]);
                assert_true(sz[0][small_first ? 4 : 1] < sz[0][small_first ? 1 : 4]);
                for (int s = 0; s < PC_SCANS; s++) {
                    if (memcmp(est[0][s], est[1][s], sizeof(est[0][s])) != 0) {
                        print_message("  scan %d differs: %g %g / %g %g\n", s, (double)est[0][s][0], (double)est[0][s][1],
                                      (double)est[1][s][0], (double)est[1][s][1]);
                        fail();
                    }
                }
                for (int i = 0; i < 2; i++) {
                    const lslam_particle_t *a = &f[0]->particle[i], *b = &f[1]->particle[i];
                    assert_int_equal(a->n_lm, b->n_lm);
                    assert_int_equal(a->n_active, b->n_active);
                    assert_int_equal(a->n_tent, b->n_tent);
                    assert_memory_equal(a->pose, b->pose, sizeof(a->pose));
                    assert_memory_equal(a->lm, b->lm, a->n_lm * sizeof(a->lm[0]));
                    assert_memory_equal(a->tent, b->tent, a->n_tent * sizeof(a->tent[0]));
                }
                assert_true(isfinite(est[1][PC_SCANS - 1][0]));
                free(f[0]);
                free(f[1]);
            }
        }
    }
}

static void names_round_trip(void **state)
{
    (void)state;
    for (int k = 0; k < LSLAM_FILTER_COUNT; k++) {
        lslam_filter_kind_t out;
        assert_int_equal(lslam_filter_parse(lslam_filter_name((lslam_filter_kind_t)k), &out), LSLAM_OK);
        assert_int_equal(out, k);
    }
    lslam_filter_kind_t out;
    assert_int_equal(lslam_filter_parse("fastslam3", &out), LSLAM_ERR_ARG);
    assert_string_equal(lslam_status_str(LSLAM_ERR_TIME), "time went backwards");
}

/* the history of the last scan (lslam_particle_parent, lslam_obs_landmark): under unknown
 * association every landmark gets its own id - whatever id the observation carries (a simulated
 * log carries the true one: a replay tool must not see it through the filter) -, matches name
 * the landmark's id, copies keep it, and after resampling particle i holds exactly the state of
 * particle parent(i) */
static void history_names_landmarks_and_parents(void **state)
{
    lslam_filter_t *f = *state;
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 8);
    p.resample_ess_frac = 1.0f; /* resample whenever the weights differ */
    p.heading_proposal = 0u;    /* headings sampled in the motion: the weights differ at once */
    assert_int_equal(lslam_init(f, &p, &k_start, 5), LSLAM_OK);
    const double pose0[3] = {0.0, 0.0, 0.0};
    /* two trees under one log id (1000): the filter must not use it; the third is beyond max_range */
    lslam_obs_t o[3] = {obs_of(pose0, 10.0, 5.0, 1000u), obs_of(pose0, 12.0, -6.0, 1000u),
                        obs_of(pose0, 50.0, 0.0, LSLAM_ID_UNKNOWN)};
    assert_int_equal(lslam_observe(f, 0, o, 3, NULL), LSLAM_OK);
    uint32_t id0[8][2];
    for (uint16_t i = 0; i < 8; i++) {
        id0[i][0] = lslam_obs_landmark(f, i, 0);
        id0[i][1] = lslam_obs_landmark(f, i, 1);
        assert_int_not_equal(id0[i][0], LSLAM_ID_UNKNOWN);
        assert_int_not_equal(id0[i][1], LSLAM_ID_UNKNOWN);
        assert_int_not_equal(id0[i][0], id0[i][1]);
        assert_int_not_equal(id0[i][0], 1000u);
        assert_int_not_equal(id0[i][1], 1000u);
        assert_int_equal(lslam_obs_landmark(f, i, 2), LSLAM_ID_UNKNOWN); /* out of range: unused */
        assert_int_equal(lslam_landmark_count(f, i), 2);
        /* the ids are those of the particle's landmarks */
        lslam_landmark_est_t a, b;
        assert_int_equal(lslam_landmark_get(f, i, 0, &a), LSLAM_OK);
        assert_int_equal(lslam_landmark_get(f, i, 1, &b), LSLAM_OK);
        assert_true((a.id == id0[i][0] && b.id == id0[i][1]) || (a.id == id0[i][1] && b.id == id0[i][0]));
        for (uint16_t j = 0; j < i; j++) { /* one counter for the filter: no id is shared */
            assert_int_not_equal(id0[i][0], id0[j][0]);
            assert_int_not_equal(id0[i][0], id0[j][1]);
        }
    }
    /* drive on and see the same two trees: each particle's matches name its ancestor's ids, and
     * after resampling particle i holds particle parent(i)'s state */
    int resampled_any = 0;
    double pose[3] = {0.0, 0.0, 0.0};
    for (int step = 1; step <= 20; step++) {
        assert_int_equal(lslam_control(f, (int64_t)(step - 1) * 500000, 2.0f, 0.05f), LSLAM_OK);
        pose[0] += 1.0 * cos(pose[2]);
        pose[1] += 1.0 * sin(pose[2]);
        pose[2] += 1.0 * tan(0.05) / 4.0;
        lslam_obs_t o2[2] = {obs_of(pose, 10.0, 5.0, LSLAM_ID_UNKNOWN), obs_of(pose, 12.0, -6.0, LSLAM_ID_UNKNOWN)};
        o2[0].bearing_rad += 0.03f * (float)(step % 3 - 1); /* uneven errors: unequal weights */
        assert_int_equal(lslam_observe(f, (int64_t)step * 500000, o2, 2, NULL), LSLAM_OK);
        uint32_t id1[8][2];
        for (uint16_t i = 0; i < 8; i++) {
            const uint16_t a = lslam_particle_parent(f, i);
            assert_true(a < 8);
            resampled_any |= a != i;
            id1[i][0] = lslam_obs_landmark(f, i, 0);
            id1[i][1] = lslam_obs_landmark(f, i, 1);
            assert_int_equal(id1[i][0], id0[a][0]);
            assert_int_equal(id1[i][1], id0[a][1]);
            lslam_pose_t pi, pa;
            assert_int_equal(lslam_particle_pose(f, i, &pi), LSLAM_OK);
            assert_int_equal(lslam_particle_pose(f, a, &pa), LSLAM_OK);
            assert_true(pi.x_m == pa.x_m && pi.y_m == pa.y_m && pi.phi_rad == pa.phi_rad);
        }
        memcpy(id0, id1, sizeof(id0));
    }
    assert_true(resampled_any);
    /* bad indices */
    assert_int_equal(lslam_particle_parent(f, 8), LSLAM_NONE);
    assert_int_equal(lslam_obs_landmark(f, 0, 2), LSLAM_ID_UNKNOWN); /* the last call had 2 observations */
    lslam_pose_t q;
    assert_int_equal(lslam_particle_pose(f, 8, &q), LSLAM_ERR_ARG);
}

/* the estimate is the weighted mixture of the particles: mean position, circular mean heading
 * (headings either side of +-pi average to pi, not 0), covariance = mean of the particles'
 * covariances + the spread of their means; the best particle is the heaviest */
static void estimate_is_the_weighted_mixture(void **state)
{
    lslam_filter_t *f = *state;
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_FASTSLAM2, 3);
    assert_int_equal(lslam_init(f, &p, &k_start, 1), LSLAM_OK);
    const double w[3] = {0.2, 0.5, 0.3};
    const double xy[3][2] = {{0.0, 0.0}, {2.0, 0.0}, {1.0, 3.0}};
    const double ph[3] = {M_PI - 0.1, -(M_PI - 0.1), M_PI - 0.2};
    const double Pxx[3] = {0.1, 0.2, 0.3}, Pxy[3] = {0.01, -0.02, 0.03}, Pyy[3] = {0.4, 0.5, 0.6};
    for (int i = 0; i < 3; i++) {
        lslam_particle_t *pt = &f->particle[i];
        pt->pose[0] = (float)xy[i][0];
        pt->pose[1] = (float)xy[i][1];
        pt->pose[2] = (float)ph[i];
        pt->Ppose[0] = (float)Pxx[i];
        pt->Ppose[1] = (float)Pxy[i];
        pt->Ppose[3] = (float)Pyy[i];
        f->pf.logw[i] = (float)log(w[i]) - 7.0f; /* between steps the weights need not peak at 0 */
    }
    double mx = 0, my = 0, sc = 0, ss = 0;
    for (int i = 0; i < 3; i++) {
        mx += w[i] * xy[i][0];
        my += w[i] * xy[i][1];
        sc += w[i] * cos(ph[i]);
        ss += w[i] * sin(ph[i]);
    }
    double c[3] = {0, 0, 0};
    for (int i = 0; i < 3; i++) {
        const double dx = xy[i][0] - mx, dy = xy[i][1] - my;
        c[0] += w[i] * (Pxx[i] + dx * dx);
        c[1] += w[i] * (Pxy[i] + dx * dy);
        c[2] += w[i] * (Pyy[i] + dy * dy);
    }
    lslam_pose_t m;
    float cov[3];
    assert_int_equal(lslam_estimate(f, &m, cov), LSLAM_OK);
    assert_float_equal(m.x_m, mx, 1e-5);
    assert_float_equal(m.y_m, my, 1e-5);
    assert_float_equal(m.phi_rad, atan2(ss, sc), 1e-5);
    assert_true(fabs(fabs(m.phi_rad) - M_PI) < 0.2);
    for (int i = 0; i < 3; i++) assert_float_equal(cov[i], c[i], 1e-5);
    assert_int_equal(lslam_best_particle(f), 1);
}

/* between scans the odometry is pre-integrated and not yet applied to the particles (lslam and
 * lslam-exact with the heading proposal, FastSLAM 2.0): every reader - the estimate with its
 * covariance, each particle's pose and position covariance - sees the state after the last control,
 * bit for bit what applying it gives, and a turning drive has moved since the scan */
static void readers_see_the_motion_since_the_last_scan(void **state)
{
    lslam_filter_t *f = *state;
    const lslam_filter_kind_t kinds[3] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_EXACT, LSLAM_FILTER_FASTSLAM2};
    const double lm[2][2] = {{10.0, 5.0}, {8.0, -6.0}};
    for (int k = 0; k < 3; k++) {
        lslam_params_t p;
        bicycle_params(&p, kinds[k], 4);
        assert_int_equal(lslam_init(f, &p, &k_start, 5), LSLAM_OK);
        const double pose[3] = {0, 0, 0};
        assert_int_equal(lslam_control(f, 0, 2.0f, 0.1f), LSLAM_OK);
        lslam_obs_t o[2];
        for (int j = 0; j < 2; j++) o[j] = obs_of(pose, lm[j][0], lm[j][1], LSLAM_ID_UNKNOWN);
        assert_int_equal(lslam_observe(f, 0, o, 2, NULL), LSLAM_OK);
        lslam_pose_t at_scan;
        assert_int_equal(lslam_estimate(f, &at_scan, NULL), LSLAM_OK);
        for (int step = 1; step <= 12; step++) {
            assert_int_equal(lslam_control(f, (int64_t)step * 50000, 2.0f, 0.1f), LSLAM_OK);
        }
        assert_true(f->ival.n > 0u); /* pending: the particles themselves have not moved */
        lslam_pose_t e, q[4];
        float cov[3], pc[4][3];
        assert_int_equal(lslam_estimate(f, &e, cov), LSLAM_OK);
        for (uint16_t i = 0; i < 4; i++) {
            assert_int_equal(lslam_particle_pose(f, i, &q[i]), LSLAM_OK);
            assert_int_equal(lslam_particle_pos_cov(f, i, pc[i]), LSLAM_OK);
        }
        lslam_flush_motion(f);
        assert_int_equal(f->ival.n, 0u);
        lslam_pose_t e2, q2;
        float cov2[3], pc2[3];
        assert_int_equal(lslam_estimate(f, &e2, cov2), LSLAM_OK);
        assert_true(e.x_m == e2.x_m && e.y_m == e2.y_m && e.phi_rad == e2.phi_rad);
        for (int c = 0; c < 3; c++) assert_true(cov[c] == cov2[c]);
        for (uint16_t i = 0; i < 4; i++) {
            assert_int_equal(lslam_particle_pose(f, i, &q2), LSLAM_OK);
            assert_int_equal(lslam_particle_pos_cov(f, i, pc2), LSLAM_OK);
            assert_true(q[i].x_m == q2.x_m && q[i].y_m == q2.y_m && q[i].phi_rad == q2.phi_rad);
            for (int c = 0; c < 3; c++) assert_true(pc[i][c] == pc2[c]);
        }
        /* 0.6 s at 2 m/s, turning: it moved and turned since the scan */
        assert_true(fabs(e.x_m - at_scan.x_m) > 1.0 && fabs(e.phi_rad - at_scan.phi_rad) > 0.01);
    }
}

/* lslam freezes a landmark unseen for active_window scans: seen at scan 1, window 3, still
 * active after scan 3, frozen at scan 4 */
static void the_active_window_freezes_after_w_scans(void **state)
{
    lslam_filter_t *f = *state;
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 1);
    p.active_window = 3;
    p.active_slots = 8;
    assert_int_equal(lslam_init(f, &p, &k_start, 1), LSLAM_OK);
    const double pose[3] = {0, 0, 0};
    lslam_obs_t both[2] = {obs_of(pose, 10.0, 5.0, LSLAM_ID_UNKNOWN), obs_of(pose, 12.0, -6.0, LSLAM_ID_UNKNOWN)};
    assert_int_equal(lslam_control(f, 0, 0.0f, 0.0f), LSLAM_OK);
    assert_int_equal(lslam_observe(f, 0, both, 2, NULL), LSLAM_OK); /* scan 1: both */
    for (int scan = 2; scan <= 4; scan++) {
        assert_int_equal(lslam_observe(f, scan * 100000, &both[1], 1, NULL), LSLAM_OK); /* the second only */
        lslam_landmark_est_t e;
        assert_int_equal(lslam_landmark_count(f, 0), 2);
        assert_int_equal(lslam_landmark_get(f, 0, 0, &e), LSLAM_OK);
        assert_int_equal(e.active, scan < 4 ? 1 : 0);
        assert_int_equal(lslam_landmark_get(f, 0, 1, &e), LSLAM_OK);
        assert_int_equal(e.active, 1);
    }
    assert_int_equal(f->cnt.frozen, 1);
}

/* every landmark of every particle is filed in the grid cell of its current estimate (the
 * association searches the grid): landmarks whose estimates cross cell boundaries as they are
 * updated, in every variant */
static void landmarks_are_filed_at_their_estimates(void **state)
{
    lslam_filter_t *f = *state;
    for (int k = 0; k < LSLAM_FILTER_COUNT; k++) {
        lslam_params_t p;
        bicycle_params(&p, (lslam_filter_kind_t)k, 3);
        p.search_radius_m = 2.0f; /* cells of 2 m: the first sightings below are 0.4 m off, across x = 10, y = 6 */
        assert_int_equal(lslam_init(f, &p, &k_start, 2), LSLAM_OK);
        const double pose[3] = {0, 0, 0};
        int crossed = 0;
        for (int scan = 0; scan < 12; scan++) {
            const double off = scan == 0 ? 0.2 : -0.2;
            lslam_obs_t o[2] = {obs_of(pose, 10.0 + off, 4.0, LSLAM_ID_UNKNOWN),
                                obs_of(pose, 14.0, 6.0 + off, LSLAM_ID_UNKNOWN)};
            assert_int_equal(lslam_control(f, scan * 100000, 0.0f, 0.0f), LSLAM_OK);
            assert_int_equal(lslam_observe(f, scan * 100000, o, 2, NULL), LSLAM_OK);
            for (uint16_t i = 0; i < p.n_particles; i++) {
                const lslam_particle_t *pt = &f->particle[i];
                assert_int_equal(pt->n_lm, 2);
                for (uint16_t l = 0; l < pt->n_lm; l++) {
                    float q[2];
                    lslam_lm_pos(f, pt, l, q);
                    assert_int_equal(pt->lm[l].cx, lslam_grid_cell(f, q[0]));
                    assert_int_equal(pt->lm[l].cy, lslam_grid_cell(f, q[1]));
                    crossed += (l == 0 && q[0] < 10.0f) || (l == 1 && q[1] < 6.0f);
                    int found = 0;
                    for (uint16_t j = pt->grid[lslam_grid_bucket(pt->lm[l].cx, pt->lm[l].cy)]; j != LSLAM_NONE;
                         j = pt->lm[j].next)
                        found += j == l;
                    assert_int_equal(found, 1);
                }
            }
        }
        assert_true(crossed > 0);
    }
}

/* max_updates: of the matched observations a particle updates with the likeliest max_updates;
 * the rest stay matched (no duplicate landmark), do not update, and are counted */
static void max_updates_bounds_the_updates(void **state)
{
    lslam_filter_t *f = *state;
    const lslam_filter_kind_t kinds[3] = {LSLAM_FILTER_FASTSLAM1, LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_PAPER};
    const double lm[5][2] = {{8, 3}, {10, -4}, {14, 6}, {18, -2}, {12, 9}};
    for (int k = 0; k < 3; k++) {
        lslam_params_t p;
        bicycle_params(&p, kinds[k], 2);
        p.max_updates = 2;
        assert_int_equal(lslam_init(f, &p, &k_start, 4), LSLAM_OK);
        const double pose[3] = {0, 0, 0};
        lslam_obs_t o[5];
        for (int j = 0; j < 5; j++) o[j] = obs_of(pose, lm[j][0], lm[j][1], LSLAM_ID_UNKNOWN);
        assert_int_equal(lslam_control(f, 0, 0.0f, 0.0f), LSLAM_OK);
        assert_int_equal(lslam_observe(f, 0, o, 5, NULL), LSLAM_OK);
        lslam_landmark_est_t before[2][5];
        for (uint16_t i = 0; i < 2; i++)
            for (uint16_t j = 0; j < 5; j++) assert_int_equal(lslam_landmark_get(f, i, j, &before[i][j]), LSLAM_OK);
        o[0].range_m += 0.05f; /* residuals, so that an update moves its landmark */
        for (int j = 1; j < 5; j++) o[j].bearing_rad += 0.004f * (float)j;
        assert_int_equal(lslam_observe(f, 100000, o, 5, NULL), LSLAM_OK);
        assert_int_equal(f->cnt.matched, 2 * 5);
        assert_int_equal(f->cnt.capped, 2 * 3);
        for (uint16_t i = 0; i < 2; i++) {
            assert_int_equal(lslam_landmark_count(f, i), 5); /* no duplicates of the unused ones */
            int moved = 0;
            for (uint16_t j = 0; j < 5; j++) {
                lslam_landmark_est_t e;
                assert_int_equal(lslam_landmark_get(f, i, j, &e), LSLAM_OK);
                moved += e.P[0] != before[i][j].P[0] || e.m[0] != before[i][j].m[0];
            }
            if (kinds[k] == LSLAM_FILTER_FASTSLAM1) {
                assert_int_equal(moved, 2); /* independent landmark filters: exactly the two updated */
            } else {
                assert_true(moved >= 2); /* correlated through the robot: the others move too */
            }
        }
        p.max_updates = LSLAM_MAX_OBS + 1;
        assert_int_equal(lslam_params_check(&p, NULL), LSLAM_ERR_CONFIG);
    }
}

/* the particles (of 100, seeds 1..10) choosing landmark A after one sighting between two
 * landmarks A (10.5, 0) and B (9.5, 0), 0.4 m from A and 0.6 m from B, the robot's position
 * uncertain by 0.5 m (wheel slip, the heading known). mode 0: A and B in the dense filter, mapped
 * from the known start; 1: the same frozen (independent of the robot); 2: mapped after a quarter
 * second of slip (correlated with the robot), then frozen */
static int planar_choosing_a(lslam_filter_t *f, uint8_t sampled, uint8_t known, int mode, double *sd_x)
{
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 100);
    p.sigma_v_mps = 0.0f;
    p.sigma_steer_rad = 0.0f;
    p.sigma_range_m = 0.005f;
    p.sigma_bearing_rad = 0.0005f;
    p.slip_m2ps = 0.25f;
    p.heading_proposal = 0;
    p.resample_ess_frac = 0.0f;
    p.known_association = known;
    p.sampled_association = sampled;
    p.active_window = mode != 0 ? 1u : 20u;
    const double pose[3] = {0, 0, 0};
    const int64_t t_map = mode == 2 ? 250000 : 0;
    int a = 0;
    for (int seed = 1; seed <= 10; seed++) {
        assert_int_equal(lslam_init(f, &p, &k_start, (uint64_t)seed), LSLAM_OK);
        assert_int_equal(lslam_control(f, 0, 0.0f, 0.0f), LSLAM_OK);
        assert_int_equal(lslam_control(f, t_map, 0.0f, 0.0f), LSLAM_OK);
        lslam_obs_t ab[2] = {obs_of(pose, 10.5, 0.0, 1u), obs_of(pose, 9.5, 0.0, 2u)};
        assert_int_equal(lslam_observe(f, t_map, ab, 2, NULL), LSLAM_OK);
        if (mode != 0) {
            /* a scan of somewhere else: A and B, unseen for one, are frozen after it */
            lslam_obs_t far = obs_of(pose, -5.0, 8.0, 3u);
            assert_int_equal(lslam_control(f, 500000, 0.0f, 0.0f), LSLAM_OK);
            assert_int_equal(lslam_observe(f, 500000, &far, 1, NULL), LSLAM_OK);
            assert_int_equal(f->particle[0].lm[0].slot, LSLAM_NONE);
        }
        assert_int_equal(lslam_control(f, 1000000, 0.0f, 0.0f), LSLAM_OK);
        *sd_x = sqrt((double)f->particle[0].P[0]);
        lslam_obs_t z = obs_of(pose, 10.1, 0.0, 2u); /* marker B's id */
        assert_int_equal(lslam_observe(f, 1000000, &z, 1, NULL), LSLAM_OK);
        for (uint16_t i = 0; i < p.n_particles; i++) {
            const lslam_landmark_t *l = f->particle[i].lm;
            assert_true(f->particle[i].n_lm >= 2 && l[0].last_seen != l[1].last_seen);
            a += l[0].last_seen > l[1].last_seen;
        }
    }
    return a;
}

/* Sampled association in the planar filter, as in 6-DoF (test_filter3): at the mean every
 * particle takes the likelier A; ranked at a position drawn from its filter, a particle takes A
 * when its draw lies on A's side of the midpoint, P = Phi(0.1 / sd_x), within 4 binomial sd of
 * 1000, dense and frozen from the known start; frozen with the correlation dropped, ranked at the
 * marginal (A for all); known association unaffected (B for all) */
static void sampled_association_tries_both_landmarks(void **state)
{
    lslam_filter_t *f = *state;
    for (int mode = 0; mode <= 2; mode++) {
        double sd;
        assert_int_equal(planar_choosing_a(f, 0, 0, mode, &sd), 1000);
        const int a = planar_choosing_a(f, 1, 0, mode, &sd);
        ASSERT_SAMPLED_SHARE(a, mode, sd);
        assert_int_equal(planar_choosing_a(f, 1, 1, mode, &sd), 0);
    }
}

/* log N(y; 0, S) in double, S packed {xx, xy, yy} */
static double ll2_d(const double S[3], double y0, double y1)
{
    const double det = S[0] * S[2] - S[1] * S[1];
    const double d2 = (S[2] * y0 * y0 - 2.0 * S[1] * y0 * y1 + S[0] * y1 * y1) / det;
    return -0.5 * d2 - 0.5 * log(det) - log(2.0 * M_PI);
}

/* the share of draws dp ~ N(0, Ppp) for which candidate A's likelihood given the draw is above
 * B's (double, M draws of the test's own generator), from the measurement model z = theta - p -
 * J eta + v alone: theta independent of p (frozen from the known start), (p, eta) jointly
 * Gaussian with Cov(p, eta) = h = (h1, h2), Var(eta) = h0, so that given p = mean + dp, eta is
 * N(h^T Pi dp, h0 - h^T Pi h) (Pi = Ppp^-1) and z is N(m - mean - dp - J E[eta | p], Pl +
 * Var(eta | p) J J^T + Q): candidate X's innovation y + dp + J E[eta | p]. cross 1: that; 0:
 * eta taken as independent of p (E = 0, Var = h0); -1: the correlation with the wrong sign */
static double share_a_given_draws(const double Ppp[3], const double h[3], const double J[2], const double Q[3],
                                  const double Pl[2][3], const double y[2][2], int cross)
{
    const double det = Ppp[0] * Ppp[2] - Ppp[1] * Ppp[1];
    const double Pi[3] = {Ppp[2] / det, -Ppp[1] / det, Ppp[0] / det};
    const double g[2] = {Pi[0] * h[1] + Pi[1] * h[2], Pi[1] * h[1] + Pi[2] * h[2]}; /* Pi h */
    const double var = cross != 0 ? h[0] - (h[1] * g[0] + h[2] * g[1]) : h[0];
    double S[2][3];
    for (int x = 0; x < 2; x++) {
        S[x][0] = Pl[x][0] + Q[0] + var * J[0] * J[0];
        S[x][1] = Pl[x][1] + Q[1] + var * J[0] * J[1];
        S[x][2] = Pl[x][2] + Q[2] + var * J[1] * J[1];
    }
    const double l00 = sqrt(Ppp[0]), l10 = Ppp[1] / l00, l11 = sqrt(Ppp[2] - l10 * l10);
    lslam_rng_t r;
    lslam_rng_seed(&r, 77);
    enum { M = 200000 };
    int a = 0;
    for (int t = 0; t < M; t++) {
        const double g0 = lslam_rng_normal(&r), g1 = lslam_rng_normal(&r);
        const double dp[2] = {l00 * g0, l10 * g0 + l11 * g1};
        const double eta = (double)cross * (g[0] * dp[0] + g[1] * dp[1]); /* E[eta | p] */
        const double sh[2] = {dp[0] + J[0] * eta, dp[1] + J[1] * eta};
        a += ll2_d(S[0], y[0][0] + sh[0], y[0][1] + sh[1]) > ll2_d(S[1], y[1][0] + sh[0], y[1][1] + sh[1]);
    }
    return (double)a / M;
}

/* Sampled association with the heading proposal: the observation's deviation term -J eta is
 * correlated with the drawn position (Cov(-J eta, p) = -J h^T), and the likelihood given the draw
 * conditions it too. Two landmarks A and B mapped from the known start and frozen (independent
 * of the robot); the robot driven 0.9 s at 3 m/s with a noisy steering (its heading deviation and
 * the position it moves correlated, along y) and a little slip; then a point seen between them,
 * B the likelier at the mean: ahead (A (12, 0.75), B (12, -0.25), the point (12, 0): J along y,
 * the correlation's direction) and to the side (A (x + 0.6, 9), B (x - 0.2, 9), the point (x, 9)
 * at the robot's x: J along x, across it, where a transposed Cov(-J eta, p) would differ); both
 * candidates within the gate of their marginal, Var(theta - p - J eta) (checked).
 * The share of 1000 particles (10 seeds, each particle alike before the scan - checked) taking A
 * is the double oracle's, from the particle's own Ppp, h, and the landmarks' marginals, within 4
 * binomial sd; the oracles without the correlation and (ahead) with its sign flipped are out of
 * that reach (the test tells them) */
static void sampled_association_conditions_the_heading_deviation(void **state)
{
    lslam_filter_t *f = *state;
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 100);
    p.sigma_v_mps = 0.0f;
    p.sigma_steer_rad = 0.15f;
    p.sigma_range_m = 0.005f;
    p.sigma_bearing_rad = 0.0005f;
    p.slip_m2ps = 0.0005f;
    p.heading_proposal = 1;
    p.sampled_association = 1;
    p.resample_ess_frac = 0.0f;
    p.active_window = 1u;
    const double start[3] = {0, 0, 0};
    const double xe = 2.7; /* where the robot ends, 0.9 s at 3 m/s */
    for (int side = 0; side <= 1; side++) {
        const double A[2] = {side ? xe + 0.6 : 12.0, side ? 9.0 : 0.75};
        const double B[2] = {side ? xe - 0.2 : 12.0, side ? 9.0 : -0.25};
        int a = 0;
        double want = 0.0, without = 0.0, flipped = 0.0, Ppp1[3] = {0}, h1[3] = {0};
        for (int seed = 1; seed <= 10; seed++) {
            assert_int_equal(lslam_init(f, &p, &k_start, (uint64_t)seed), LSLAM_OK);
            assert_int_equal(lslam_control(f, 0, 0.0f, 0.0f), LSLAM_OK);
            lslam_obs_t ab[2] = {obs_of(start, A[0], A[1], LSLAM_ID_UNKNOWN), obs_of(start, B[0], B[1], LSLAM_ID_UNKNOWN)};
            assert_int_equal(lslam_observe(f, 0, ab, 2, NULL), LSLAM_OK);
            lslam_obs_t far = obs_of(start, -5.0, -8.0, LSLAM_ID_UNKNOWN); /* A and B frozen after it */
            assert_int_equal(lslam_observe(f, 0, &far, 1, NULL), LSLAM_OK);
            assert_int_equal(f->particle[0].lm[0].slot, LSLAM_NONE);
            assert_int_equal(f->particle[0].lm[1].slot, LSLAM_NONE);
            for (int k = 1; k <= 10; k++) assert_int_equal(lslam_control(f, 100000 * k, 3.0f, 0.0f), LSLAM_OK);
            lslam_flush_motion(f); /* the interval applied: the state the association sees */
            const lslam_particle_t *pt = &f->particle[0];
            const uint16_t st = f->dense_stride;
            const double pose[3] = {pt->pose[0], pt->pose[1], pt->pose[2]};
            assert_true(fabs(pose[0] - xe) < 1e-3 && fabs(pose[1]) < 1e-6 && fabs(pose[2]) < 1e-6);
            lslam_obs_t z = obs_of(pose, side ? pose[0] : 12.0, side ? 9.0 : 0.0, LSLAM_ID_UNKNOWN);
            const double Ppp[3] = {pt->P[packed_index(st, 0, 0)], pt->P[packed_index(st, 0, 1)],
                                   pt->P[packed_index(st, 1, 1)]};
            const double h[3] = {pt->hp[0], pt->hp[1], pt->hp[2]};
            for (uint16_t i = 1; i < p.n_particles; i++) /* the particles alike before the scan */
                assert_true(f->particle[i].hp[2] == pt->hp[2] && f->particle[i].P[packed_index(st, 1, 1)] == (float)Ppp[2]);
            if (seed == 1) {
                /* the oracle from particle 0 of seed 1 (the heading is not sampled between
                 * scans, the slip is in the filter: every seed starts the scan alike - checked) */
                memcpy(Ppp1, Ppp, sizeof(Ppp1));
                memcpy(h1, h, sizeof(h1));
                float zr[2], Qf[3];
                lslam_rb_to_rel(z.range_m, z.bearing_rad, pt->pose[2], p.sigma_range_m, p.sigma_bearing_rad, zr, Qf);
                const double J[2] = {-zr[1], zr[0]}, Q[3] = {Qf[0], Qf[1], Qf[2]};
                double Pl[2][3], y[2][2];
                for (int x = 0; x < 2; x++) {
                    const lslam_landmark_t *l = &pt->lm[x];
                    for (int q = 0; q < 3; q++) Pl[x][q] = l->P[q];
                    y[x][0] = zr[0] - (l->m[0] - pt->x[0]);
                    y[x][1] = zr[1] - (l->m[1] - pt->x[1]);
                    assert_true(l->Pdep[0] == 0.0f && l->Pdep[1] == 0.0f && l->Pdep[2] == 0.0f); /* independent */
                    /* the marginal: Pl + Ppp + h0 J J^T + h J^T + J h^T + Q; within the gate */
                    const double Sm[3] = {Pl[x][0] + Ppp[0] + h[0] * J[0] * J[0] + 2.0 * h[1] * J[0] + Q[0],
                                          Pl[x][1] + Ppp[1] + h[0] * J[0] * J[1] + h[1] * J[1] + h[2] * J[0] + Q[1],
                                          Pl[x][2] + Ppp[2] + h[0] * J[1] * J[1] + 2.0 * h[2] * J[1] + Q[2]};
                    const double dm = Sm[0] * Sm[2] - Sm[1] * Sm[1];
                    const double d2 = (Sm[2] * y[x][0] * y[x][0] - 2.0 * Sm[1] * y[x][0] * y[x][1] + Sm[0] * y[x][1] * y[x][1]) / dm;
                    assert_true(d2 < 0.9 * p.gate_chi2);
                }
                want = share_a_given_draws(Ppp, h, J, Q, Pl, (const double (*)[2])y, 1);
                without = share_a_given_draws(Ppp, h, J, Q, Pl, (const double (*)[2])y, 0);
                flipped = share_a_given_draws(Ppp, h, J, Q, Pl, (const double (*)[2])y, -1);
                print_message("  %s: position sd %.3f / %.3f m, heading sd %.4f rad, corr(p_y, eta) %.2f\n",
                              side ? "to the side" : "ahead", sqrt(Ppp[0]), sqrt(Ppp[2]), sqrt(h[0]),
                              h[2] / sqrt(h[0] * Ppp[2]));
            } else {
                assert_memory_equal(Ppp, Ppp1, sizeof(Ppp));
                assert_memory_equal(h, h1, sizeof(h));
            }
            assert_int_equal(lslam_observe(f, 1000000, &z, 1, NULL), LSLAM_OK);
            for (uint16_t i = 0; i < p.n_particles; i++) {
                const lslam_landmark_t *l = f->particle[i].lm;
                assert_true(l[0].last_seen != l[1].last_seen);
                a += l[0].last_seen > l[1].last_seen;
            }
        }
        /* the test tells the correlation from none (both geometries) and from its sign flipped
         * (ahead: to the side, dp_x and dp_y independent, the sign does not change the spread) */
        ASSERT_ORACLE_SHARE(a, want, without, flipped, !side);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_refused_parameter_is_named),
        cmocka_unit_test_setup_teardown(bad_parameters_are_refused, setup, teardown),
        cmocka_unit_test_setup_teardown(uninitialised_filter_is_refused, setup, teardown),
        cmocka_unit_test_setup_teardown(bad_inputs_change_nothing, setup, teardown),
        cmocka_unit_test_setup_teardown(the_step_report_says_what_went_wrong, setup, teardown),
        cmocka_unit_test_setup_teardown(fastslam1_headings_spread_with_the_steering_noise, setup, teardown),
        cmocka_unit_test_setup_teardown(time_going_backwards_is_refused, setup, teardown),
        cmocka_unit_test_setup_teardown(a_time_jump_is_a_gap_not_a_flight, setup, teardown),
        cmocka_unit_test_setup_teardown(every_weight_underflowing_resets_them, setup, teardown),
        cmocka_unit_test_setup_teardown(every_variant_runs, setup, teardown),
        cmocka_unit_test_setup_teardown(history_names_landmarks_and_parents, setup, teardown),
        cmocka_unit_test_setup_teardown(estimate_is_the_weighted_mixture, setup, teardown),
        cmocka_unit_test_setup_teardown(readers_see_the_motion_since_the_last_scan, setup, teardown),
        cmocka_unit_test_setup_teardown(the_active_window_freezes_after_w_scans, setup, teardown),
        cmocka_unit_test_setup_teardown(landmarks_are_filed_at_their_estimates, setup, teardown),
        cmocka_unit_test_setup_teardown(max_updates_bounds_the_updates, setup, teardown),
        cmocka_unit_test_setup_teardown(sampled_association_tries_both_landmarks, setup, teardown),
        cmocka_unit_test_setup_teardown(sampled_association_conditions_the_heading_deviation, setup, teardown),
        cmocka_unit_test(names_round_trip),
        cmocka_unit_test(copies_between_particles_of_different_sizes),
    };
    return cmocka_run_group_tests_name("filter", tests, NULL, NULL);
}
