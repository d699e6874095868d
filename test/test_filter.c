/* Public API contract: parameter checks, input checks that leave the state untouched, time
 * handling, counters, read-out functions, and a short run of every variant. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "helpers.h"
#include "internal.h"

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
    EXPECT_CONFIG(p.retire_chi2 = 0.0f); /* (0, inf): a Mahalanobis^2 */
    EXPECT_CONFIG(p.retire_chi2 = NAN);
    EXPECT_CONFIG(p.retire_chi2 = INFINITY);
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

/* odometry as it comes: a vehicle standing (|speed| and, for a robot, |yaw rate| within the
 * standstill bounds: a wheel encoder's or a gyro's bias) does not move or spread - every kind, the
 * car and the rate model, each particle's pose and covariance to the bit over 10 s of biased
 * standing; the intervals counted; just beyond the bounds (or with them off) the same odometry
 * moves it */
static void a_standing_vehicle_does_not_drift(void **state)
{
    lslam_filter_t *f = *state;
    for (int rate = 0; rate <= 1; rate++) {
        for (int k = 0; k < LSLAM_FILTER_COUNT; k++) {
            for (int on = 0; on <= 1; on++) {
                lslam_params_t p;
                bicycle_params(&p, (lslam_filter_kind_t)k, 4);
                if (rate) p.vehicle = lslam_vehicle_rate(0.0f, 0.0f);
                p.standstill_mps = on ? 0.02f : 0.0f;
                p.standstill_rps = on ? 0.01f : 0.0f;
                assert_int_equal(lslam_init(f, &p, &k_start, 3), LSLAM_OK);
                const double pose[3] = {0, 0, 0};
                const lslam_obs_t o = obs_of(pose, 8.0, 3.0, LSLAM_ID_UNKNOWN);
                assert_int_equal(lslam_control(f, 0, 1.0f, 0.0f), LSLAM_OK);
                assert_int_equal(lslam_observe(f, 500000, &o, 1, NULL), LSLAM_OK);
                /* it stops: the first biased sample ends the last moving interval (a control holds
                 * until the next) */
                assert_int_equal(lslam_control(f, 600000, 0.015f, rate ? 0.008f : 0.004f), LSLAM_OK);
                lslam_pose_t before[4], after[4];
                float cb[4][3], ca[4][3];
                for (uint16_t i = 0; i < 4; i++) {
                    assert_int_equal(lslam_particle_pose(f, i, &before[i]), LSLAM_OK);
                    assert_int_equal(lslam_particle_pos_cov(f, i, cb[i]), LSLAM_OK);
                }
                const uint32_t c0 = lslam_counters(f)->standstill;
                /* 10 s standing: the odometry reports its bias alone */
                for (int s = 2; s <= 101; s++) {
                    assert_int_equal(lslam_control(f, 500000 + s * 100000, 0.015f, rate ? 0.008f : 0.004f), LSLAM_OK);
                }
                for (uint16_t i = 0; i < 4; i++) {
                    assert_int_equal(lslam_particle_pose(f, i, &after[i]), LSLAM_OK);
                    assert_int_equal(lslam_particle_pos_cov(f, i, ca[i]), LSLAM_OK);
                }
                const int same = memcmp(before, after, sizeof(before)) == 0 && memcmp(cb, ca, sizeof(cb)) == 0;
                assert_int_equal(same, on); /* off: the bias and the noise move and spread it */
                assert_int_equal(lslam_counters(f)->standstill - c0, on ? 100u : 0u);
                if (on) {
                    /* beyond the bounds: it moves (a speed just above; a robot turning on the spot) */
                    assert_int_equal(lslam_control(f, 500000 + 102 * 100000, 0.03f, 0.0f), LSLAM_OK);
                    assert_int_equal(lslam_control(f, 500000 + 103 * 100000, 0.0f, rate ? 0.5f : 0.0f), LSLAM_OK);
                    assert_int_equal(lslam_control(f, 500000 + 104 * 100000, 0.0f, 0.0f), LSLAM_OK);
                    lslam_pose_t moved;
                    assert_int_equal(lslam_particle_pose(f, 0, &moved), LSLAM_OK);
                    assert_true(memcmp(&moved, &after[0], sizeof(moved)) != 0);
                    /* standing until the 0.03 m/s sample; then the car's (0, 0) stands again, the
                     * robot's turn on the spot does not */
                    assert_int_equal(lslam_counters(f)->standstill - c0, rate ? 101u : 102u);
                }
            }
        }
    }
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

/* the log weights a reader gets (lslam_log_weight) are the set's own: relative to the heaviest
 * (0 there, the best particle's), the estimate's mean is their mixture, every one 0 after a scan
 * that resampled, -INFINITY for a bad index or NULL */
static void log_weights_are_the_sets_own(void **state)
{
    lslam_filter_t *f = *state;
    for (int resample = 0; resample < 2; resample++) {
        lslam_params_t p;
        bicycle_params(&p, LSLAM_FILTER_LSLAM, 8);
        p.resample_ess_frac = resample ? 1.0f : 0.0f;
        p.heading_proposal = 0u; /* headings sampled in the motion: the weights differ at once */
        assert_int_equal(lslam_init(f, &p, &k_start, 9), LSLAM_OK);
        double pose[3] = {0.0, 0.0, 0.0};
        for (int step = 0; step <= 6; step++) {
            assert_int_equal(lslam_control(f, (int64_t)step * 500000, 2.0f, 0.05f), LSLAM_OK);
            lslam_obs_t o[2] = {obs_of(pose, 10.0, 5.0, LSLAM_ID_UNKNOWN), obs_of(pose, 12.0, -6.0, LSLAM_ID_UNKNOWN)};
            o[0].bearing_rad += 0.03f * (float)(step % 3 - 1);
            assert_int_equal(lslam_observe(f, (int64_t)step * 500000 + 1, o, 2, NULL), LSLAM_OK);
            pose[0] += 1.0 * cos(pose[2]);
            pose[1] += 1.0 * sin(pose[2]);
            pose[2] += 1.0 * tan(0.05) / 4.0;
        }
        double sw = 0.0, mx = 0.0, my = 0.0, top = -INFINITY;
        int below = 0;
        for (uint16_t i = 0; i < 8; i++) {
            const double lw = (double)lslam_log_weight(f, i);
            assert_true(lw <= 0.0);
            below += lw < -1e-3;
            top = fmax(top, lw);
            lslam_pose_t pi;
            assert_int_equal(lslam_particle_pose(f, i, &pi), LSLAM_OK);
            sw += exp(lw);
            mx += exp(lw) * pi.x_m;
            my += exp(lw) * pi.y_m;
        }
        assert_true(top == 0.0);
        assert_true(lslam_log_weight(f, lslam_best_particle(f)) == 0.0f);
        if (resample) {
            assert_int_equal(below, 0); /* the last scan resampled: equal weights */
            assert_true(lslam_counters(f)->resamples > 0u);
        } else {
            assert_true(below > 0); /* never resampled: the weights differ */
            assert_int_equal(lslam_counters(f)->resamples, 0);
        }
        lslam_pose_t m;
        assert_int_equal(lslam_estimate(f, &m, NULL), LSLAM_OK);
        assert_float_equal(m.x_m, mx / sw, 1e-4);
        assert_float_equal(m.y_m, my / sw, 1e-4);
    }
    assert_true(isinf(lslam_log_weight(f, 8)) && lslam_log_weight(f, 8) < 0.0f);
    assert_true(isinf(lslam_log_weight(NULL, 0)) && lslam_log_weight(NULL, 0) < 0.0f);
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_refused_parameter_is_named),
        cmocka_unit_test_setup_teardown(bad_parameters_are_refused, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(uninitialised_filter_is_refused, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(bad_inputs_change_nothing, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(the_step_report_says_what_went_wrong, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(a_standing_vehicle_does_not_drift, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(fastslam1_headings_spread_with_the_steering_noise, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(time_going_backwards_is_refused, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(a_time_jump_is_a_gap_not_a_flight, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(every_weight_underflowing_resets_them, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(every_variant_runs, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(log_weights_are_the_sets_own, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(history_names_landmarks_and_parents, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(estimate_is_the_weighted_mixture, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(readers_see_the_motion_since_the_last_scan, filter_setup, filter_teardown),
        cmocka_unit_test(names_round_trip),
        cmocka_unit_test(copies_between_particles_of_different_sizes),
    };
    return cmocka_run_group_tests_name("filter", tests, NULL, NULL);
}
