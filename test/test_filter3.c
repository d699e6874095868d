/* The 6-DoF filter's contract beyond the oracle (test_oracle3): refused inputs change nothing
 * and are counted, a full dense filter or landmark table is counted and loses nothing already
 * mapped, the bounded variant (exact while nothing freezes; freezing keeps the marginal; its
 * covariances never below the exact filter's), the sampled rotations spread as the rate noise
 * says, resampling copies whole particles, the estimate. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "helpers.h"
#include "lslam/filter3.h"
#include "lslam/model3.h"

static const float k_p0[3] = {1.0f, 2.0f, 3.0f};
static const float k_R0[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};

static lslam3_filter_t *new_filter3(void)
{
    lslam3_filter_t *f = calloc(1, sizeof(lslam3_filter_t));
    assert_non_null(f);
    return f;
}

/* a few landmarks ahead of the start, seen from it */
static uint16_t some_obs(lslam3_obs_t *o, uint16_t n, uint32_t id0)
{
    for (uint16_t k = 0; k < n; k++) {
        o[k].range_m = 2.0f + 0.1f * (float)k;
        o[k].az_rad = -0.5f + 0.07f * (float)k;
        o[k].el_rad = 0.3f - 0.05f * (float)k;
        o[k].id = id0 + k;
    }
    return n;
}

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
    assert_int_equal(lslam3_observe(f, 1100000, obs, some_obs(obs, 6, 0)), LSLAM_OK);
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
    assert_int_equal(lslam3_observe(f, 1200000, obs, LSLAM3_MAX_OBS + 1), LSLAM_ERR_CAPACITY);
    assert_int_equal(lslam3_observe(f, 1200000, NULL, 2), LSLAM_ERR_ARG);
    assert_int_equal(lslam3_observe(f, 1000000, obs, 3), LSLAM_ERR_TIME);
    some_obs(obs, 3, 0);
    obs[1].range_m = 0.0f;
    assert_int_equal(lslam3_observe(f, 1200000, obs, 3), LSLAM_ERR_NUMERIC);
    obs[1].range_m = 2.0f;
    obs[2].el_rad = INFINITY;
    assert_int_equal(lslam3_observe(f, 1200000, obs, 3), LSLAM_ERR_NUMERIC);
    obs[2].el_rad = 0.1f;
    obs[0].range_m = 2e3f;
    assert_int_equal(lslam3_observe(f, 1200000, obs, 3), LSLAM_ERR_LIMIT);
    obs[0].range_m = 1e-38f; /* nearer than min_obs_range_m: its covariance would underflow */
    assert_int_equal(lslam3_observe(f, 1200000, obs, 3), LSLAM_ERR_LIMIT);
    obs[0].range_m = 2.0f;
    /* angles outside their domains by more than 5 sigma (3 deg): an elevation past the pole, an
     * azimuth beyond 2 pi */
    obs[2].el_rad = 0.5f * 3.14159265f + 0.3f;
    assert_int_equal(lslam3_observe(f, 1200000, obs, 3), LSLAM_ERR_NUMERIC);
    obs[2].el_rad = -0.5f * 3.14159265f - 0.3f;
    assert_int_equal(lslam3_observe(f, 1200000, obs, 3), LSLAM_ERR_NUMERIC);
    obs[2].el_rad = 0.1f;
    obs[1].az_rad = 2.0f * 3.14159265f + 0.3f;
    assert_int_equal(lslam3_observe(f, 1200000, obs, 3), LSLAM_ERR_NUMERIC);
    obs[1].az_rad = -1e30f;
    assert_int_equal(lslam3_observe(f, 1200000, obs, 3), LSLAM_ERR_NUMERIC);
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
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2), LSLAM_ERR_NUMERIC);
    pts[1].Q[1] = 0.0f;
    pts[1].Q[5] = -0.01f;
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2), LSLAM_ERR_NUMERIC);
    pts[1].Q[5] = 0.01f;
    pts[1].z[2] = NAN;
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2), LSLAM_ERR_NUMERIC);
    pts[1].z[2] = 2e3f;
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2), LSLAM_ERR_LIMIT);
    const float z1[3] = {pts[1].z[0], pts[1].z[1], pts[1].z[2]};
    pts[1].z[0] = pts[1].z[1] = 0.0f;
    pts[1].z[2] = 0.001f;
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2), LSLAM_ERR_LIMIT);
    memcpy(pts[1].z, z1, sizeof(z1));
    pts[1].z[2] = 0.3f;
    /* positive definite but one eigenvalue below min_point_sigma_m^2 (1e-8 m^2): along z, and
     * along x - y (a correlation of nearly 1, every variance large) */
    pts[1].Q[5] = 1e-9f;
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2), LSLAM_ERR_LIMIT);
    pts[1].Q[5] = 0.01f;
    pts[1].Q[1] = 0.01f - 1e-9f;
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2), LSLAM_ERR_LIMIT);
    pts[1].Q[1] = 0.0f;
    pts[1].Q[3] = 2e6f; /* sigma_y 1.4 km, beyond max_obs_range_m (1 km) */
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2), LSLAM_ERR_LIMIT);
    pts[1].Q[3] = 0.01f;
    assert_int_equal(lslam3_observe_points(f, 1000000, pts, 2), LSLAM_ERR_TIME);
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, LSLAM3_MAX_OBS + 1), LSLAM_ERR_CAPACITY);
    assert_int_equal(lslam3_observe_points(f, 1200000, NULL, 1), LSLAM_ERR_ARG);
    assert_true(same_but_counters(f, before));
    assert_int_equal(lslam3_counters(f)->rejected_inputs - rej1, 12);
    /* and the valid points go in */
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2), LSLAM_OK);
    free(f);
    free(before);
}

/* exact variant, more landmarks than the dense filter holds: the rest are counted, the mapped
 * ones kept */
static void a_full_dense_filter_is_counted(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.kind = LSLAM_FILTER_LSLAM_EXACT;
    prm.n_particles = 2;
    prm.known_association = 1; /* every id a new landmark */
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
    lslam3_obs_t obs[LSLAM3_MAX_OBS];
    uint32_t id = 0;
    int64_t t = 0;
    while (id < LSLAM3_MAX_ACTIVE + 10u) {
        const uint16_t n = some_obs(obs, 5, id);
        assert_int_equal(lslam3_observe(f, t, obs, n), LSLAM_OK);
        id += n;
        t += 100000;
    }
    for (uint16_t i = 0; i < prm.n_particles; i++) {
        assert_int_equal(lslam3_landmark_count(f, i), LSLAM3_MAX_ACTIVE);
        uint32_t lid;
        assert_int_equal(lslam3_landmark(f, i, LSLAM3_MAX_ACTIVE - 1u, NULL, NULL, &lid), LSLAM_OK);
        assert_int_equal(lid, LSLAM3_MAX_ACTIVE - 1u);
    }
    assert_int_equal(lslam3_counters(f)->pool_full, (id - LSLAM3_MAX_ACTIVE) * prm.n_particles);
    assert_int_equal(lslam3_landmark(f, 0, LSLAM3_MAX_ACTIVE, NULL, NULL, NULL), LSLAM_ERR_ARG);
    free(f);
}

/* bounded variant with the rotation proposal, every slot holding a landmark seen in this scan: a
 * frozen landmark matched again finds no slot to re-enter (dense_full) and its observation
 * weighs p0 as an ignored one - it is decided ignored, not left matched without an update */
static void a_reentry_without_a_slot_weighs_as_ignored(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.n_particles = 1;
    prm.active_slots = 2;
    prm.known_association = 1;
    prm.rotation_proposal = 1;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
    lslam3_obs_t obs[3];
    const uint16_t n = some_obs(obs, 3, 7u);
    const float u[6] = {0.0f, 0.0f, 0.0f, 0, 0, 0};
    assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
    assert_int_equal(lslam3_observe(f, 0, obs, n), LSLAM_OK); /* two active, the third frozen */
    assert_int_equal(lslam3_active_count(f, 0), 2);
    assert_int_equal(lslam3_landmark_count(f, 0), 3);
    const uint32_t full0 = lslam3_counters(f)->dense_full;
    assert_int_equal(lslam3_control(f, 100000, u), LSLAM_OK);
    assert_int_equal(lslam3_observe(f, 100000, obs, n), LSLAM_OK);
    assert_int_equal(lslam3_counters(f)->dense_full, full0 + 1u);
    int ignored = 0;
    for (uint16_t k = 0; k < n; k++) {
        ignored += f->as.decision[k] == 3 /* LSLAM_DEC_IGNORE */;
    }
    assert_int_equal(ignored, 1);
    assert_int_equal(lslam3_counters(f)->updates, 2u);
    free(f);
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
        assert_int_equal(lslam3_observe(f, t, obs, n), LSLAM_OK);
        for (uint16_t i = 0; i < prm.n_particles; i++) assert_true(lslam3_active_count(f, i) <= 4u);
        id += n;
        t += 100000;
    }
    for (uint16_t i = 0; i < prm.n_particles; i++) {
        assert_int_equal(lslam3_landmark_count(f, i), LSLAM3_MAX_LANDMARKS);
        uint32_t lid;
        assert_int_equal(lslam3_landmark(f, i, LSLAM3_MAX_LANDMARKS - 1u, NULL, NULL, &lid), LSLAM_OK);
        assert_int_equal(lid, LSLAM3_MAX_LANDMARKS - 1u);
    }
    const lslam3_counters_t *c = lslam3_counters(f);
    assert_int_equal(c->pool_full, (id - LSLAM3_MAX_LANDMARKS) * prm.n_particles);
    /* each scan but the first froze the 4 active ones to make room (its fifth started frozen) */
    assert_int_equal(c->frozen, ((LSLAM3_MAX_LANDMARKS + 4u) / 5u - 1u) * 4u * prm.n_particles);
    free(f);
}

/* a drive around a ring of landmarks, seen ahead within +-45 deg and 4 m: each leaves the view and
 * comes back a lap later. `R_given`: every particle gets the true rotation (rotation aiding) */
#define RING 24
static void ring_drive(lslam3_filter_t *f, int steps, int aided, void (*after)(lslam3_filter_t *, int, void *),
                       void *ctx)
{
    const float r = 3.0f, v = 0.5f, dt = 0.2f;
    const float w = v / r; /* yaw rate: the airplane banks 90 deg and pitches */
    float p[3] = {k_p0[0], k_p0[1], k_p0[2]};
    float R[9];
    memcpy(R, k_R0, sizeof(R));
    const float bank[3] = {1.5707963f, 0, 0};
    lslam_r3_rotate_body(R, bank);
    float Rf[9];
    for (int k = 0; k < steps; k++) {
        const int64_t t = (int64_t)k * 200000;
        /* the truth: a level circle (the body Y axis vertical: pitching turns the vehicle) */
        /* turning left, about the centre p0 + r y; the rigid body's velocity noise on all 3 axes */
        const float ua[6] = {v, 0.0f, w, 0, 0, 0};
        const float ur[6] = {v, 0.0f, 0.0f, 0.0f, w, 0.0f};
        const float *u = f->prm.motion == LSLAM3_MOTION_RIGID ? ur : ua;
        memcpy(Rf, R, sizeof(Rf));
        if (aided) {
            assert_int_equal(lslam3_control_aided(f, t, u, Rf), LSLAM_OK);
        } else {
            assert_int_equal(lslam3_control(f, t, u), LSLAM_OK);
        }
        lslam3_obs_t obs[LSLAM3_MAX_OBS];
        uint16_t n = 0;
        for (int j = 0; j < RING && n < LSLAM3_MAX_OBS; j++) {
            const float a = 6.2831853f * (float)j / RING;
            const float lm[3] = {k_p0[0] + 4.5f * cosf(a), k_p0[1] + r + 4.5f * sinf(a), k_p0[2] + 0.5f * (float)(j % 3)};
            const float dw[3] = {lm[0] - p[0], lm[1] - p[1], lm[2] - p[2]};
            float b[3];
            for (int i = 0; i < 3; i++) b[i] = R[i] * dw[0] + R[3 + i] * dw[1] + R[6 + i] * dw[2];
            const float rng = sqrtf(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
            const float az = atan2f(b[1], b[0]), el = atan2f(b[2], hypotf(b[0], b[1]));
            if (rng > 4.0f || fabsf(az) > 0.785f || fabsf(el) > 0.785f) continue;
            obs[n].range_m = rng;
            obs[n].az_rad = az;
            obs[n].el_rad = el;
            obs[n].id = (uint32_t)j;
            n++;
        }
        assert_int_equal(lslam3_observe(f, t, obs, n), LSLAM_OK);
        if (after != NULL) after(f, k, ctx);
        (void)lslam_airplane_step(p, R, v, 0.0f, w, dt);
    }
}

static void ring_params(lslam3_params_t *prm, uint32_t variant)
{
    lslam3_params_default(prm);
    prm->kind = variant;
    prm->n_particles = 3;
    prm->known_association = 1;
}

/* FastSLAM 2.0 weighs a particle by its proposal's predictive density, once: the landmark EKF
 * updated after the draw adds nothing to the weight. Two particles at the known start (no motion,
 * so the pose Gaussian is 0 and the predictive density is N(y; 0, R^T P R + Q) exactly), one
 * landmark each, the second's mean moved: their log weights differ by the two densities' logs */
static void fastslam2_weighs_each_match_once(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.kind = LSLAM_FILTER_FASTSLAM2;
    prm.n_particles = 2;
    prm.known_association = 1;
    prm.resample_ess_frac = 0.0f; /* the weights kept */
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
    lslam3_point_t pt = {{2.0f, 0.5f, -0.3f}, {0.02f, 0.004f, 0.0f, 0.03f, 0.0f, 0.01f}, 9u};
    assert_int_equal(lslam3_observe_points(f, 0, &pt, 1), LSLAM_OK); /* mapped at p0 + z */
    f->particle[1].lm[0].m[0] += 0.4f;
    f->particle[1].lm[0].m[2] -= 0.2f;
    pt.z[0] += 0.05f; /* the second sighting, a little off */
    double ll[2];
    for (int i = 0; i < 2; i++) {
        float m[3], P[6];
        assert_int_equal(lslam3_landmark(f, (uint16_t)i, 0, m, P, NULL), LSLAM_OK);
        const double S[6] = {(double)P[0] + pt.Q[0], (double)P[1] + pt.Q[1], (double)P[2] + pt.Q[2],
                             (double)P[3] + pt.Q[3], (double)P[4] + pt.Q[4], (double)P[5] + pt.Q[5]};
        const double y[3] = {pt.z[0] - (m[0] - k_p0[0]), pt.z[1] - (m[1] - k_p0[1]), pt.z[2] - (m[2] - k_p0[2])};
        /* S^-1 by cofactors (R = I) */
        const double a = S[0], b = S[1], c = S[2], d = S[3], e = S[4], g = S[5];
        const double det = a * (d * g - e * e) - b * (b * g - e * c) + c * (b * e - d * c);
        const double I[6] = {(d * g - e * e) / det, (c * e - b * g) / det, (b * e - c * d) / det,
                             (a * g - c * c) / det, (b * c - a * e) / det, (a * d - b * b) / det};
        const double q = y[0] * (I[0] * y[0] + I[1] * y[1] + I[2] * y[2]) +
                         y[1] * (I[1] * y[0] + I[3] * y[1] + I[4] * y[2]) +
                         y[2] * (I[2] * y[0] + I[4] * y[1] + I[5] * y[2]);
        ll[i] = -0.5 * (q + log(det) + 3.0 * log(6.283185307179586));
    }
    assert_int_equal(lslam3_observe_points(f, 0, &pt, 1), LSLAM_OK);
    const double got = (double)lslam3_log_weight(f, 1) - (double)lslam3_log_weight(f, 0);
    print_message("  log weight difference %.4f, the predictive densities' %.4f\n", got, ll[1] - ll[0]);
    assert_true(fabs(ll[1] - ll[0]) > 1.0); /* the check can see a double count */
    assert_true(fabs(got - (ll[1] - ll[0])) < 1e-3 * fabs(ll[1] - ll[0]) + 1e-3);
    free(f);
}

/* the rotation given (aiding) takes the whole rotation out of FastSLAM 2.0's pose Gaussian: its
 * rotation block and its cross terms with the position, not only the latter */
static void an_aided_rotation_clears_the_pose_gaussians_rotation(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.kind = LSLAM_FILTER_FASTSLAM2;
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.n_particles = 1;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
    const float u[6] = {1.0f, 0.2f, 0.0f, 0.1f, 0.0f, 0.2f};
    for (int k = 0; k < 5; k++) {
        assert_int_equal(lslam3_control(f, (int64_t)k * 100000, u), LSLAM_OK);
    }
    const lslam3_particle_t *pt = &f->particle[0];
    assert_true(pt->P[6 * 4 + 4] > 0.0f && pt->P[6 * 0 + 4] != 0.0f); /* a rotation variance, a cross term */
    const float Rg[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    assert_int_equal(lslam3_control_aided(f, 500000, u, Rg), LSLAM_OK);
    for (int a = 0; a < 6; a++) {
        for (int b = 3; b < 6; b++) {
            assert_true(pt->P[6 * a + b] == 0.0f && pt->P[6 * b + a] == 0.0f);
        }
    }
    assert_true(pt->P[0] > 0.0f); /* the position's own block kept */
    free(f);
}

/* the landmark EKFs' azimuth innovation is wrapped: a landmark straight behind, mapped at azimuth
 * pi - 0.01 and seen again at -pi + 0.01 (0.02 rad away, not 6.26), barely moves */
static void fastslam_azimuth_innovation_is_wrapped(void **state)
{
    (void)state;
    const lslam_filter_kind_t kinds[2] = {LSLAM_FILTER_FASTSLAM1, LSLAM_FILTER_FASTSLAM2};
    for (int v = 0; v < 2; v++) {
        lslam3_filter_t *f = new_filter3();
        lslam3_params_t prm;
        lslam3_params_default(&prm);
        prm.kind = kinds[v];
        prm.n_particles = 1;
        prm.known_association = 1;
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
        lslam3_obs_t o = {3.0f, 3.1315927f, 0.1f, 4u};
        assert_int_equal(lslam3_observe(f, 0, &o, 1), LSLAM_OK);
        float m0[3], m1[3];
        assert_int_equal(lslam3_landmark(f, 0, 0, m0, NULL, NULL), LSLAM_OK);
        o.az_rad = -3.1315927f;
        assert_int_equal(lslam3_observe(f, 0, &o, 1), LSLAM_OK);
        assert_int_equal(lslam3_landmark(f, 0, 0, m1, NULL, NULL), LSLAM_OK);
        const double d = sqrt((double)(m1[0] - m0[0]) * (m1[0] - m0[0]) + (double)(m1[1] - m0[1]) * (m1[1] - m0[1]) +
                              (double)(m1[2] - m0[2]) * (m1[2] - m0[2]));
        assert_true(d < 0.05); /* half the 0.06 m between the two sightings */
        assert_int_equal(lslam3_counters(f)->numeric_faults, 0);
        free(f);
    }
}

/* the association's Mahalanobis distance and log-likelihood under the rotation proposal, against
 * a double-precision reference built from the particle's own prior: z = theta - p + J eta with
 * J = [z]x R, so S = P_tt - P_tp - P_pt + P_pp + Q + J Seta J^T - Cpe J^T - J Cpe^T, where Cpe =
 * Cov(p, eta) is asymmetric after a turning drive; unknown association (the gated candidate), and
 * a frozen landmark (S = P_l + P_pp + Q + the deviation's part) */
static void the_association_distance_is_the_joint_gaussians(void **state)
{
    (void)state;
    for (int frozen = 0; frozen <= 1; frozen++) {
        lslam3_filter_t *f = new_filter3();
        lslam3_params_t prm;
        lslam3_params_default(&prm);
        prm.kind = LSLAM_FILTER_LSLAM;
        prm.motion = LSLAM3_MOTION_RIGID;
        prm.n_particles = 1;
        prm.rotation_proposal = 1;
        prm.sampled_association = 0;
        prm.gate_chi2 = 50.0f;
        prm.new_chi2 = 50.0f;
        prm.active_window = (uint16_t)(frozen ? 1 : 0); /* frozen at the end of its first scan */
        for (int c = 0; c < 3; c++) prm.sigma_w_rps[c] = 0.05f + 0.02f * (float)c;
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
        const float u[6] = {1.0f, 0.3f, -0.2f, 0.2f, -0.3f, 0.4f};
        lslam3_point_t pt = {{2.0f, 0.7f, -0.4f}, {0.02f, 0.005f, -0.003f, 0.03f, 0.004f, 0.015f}, LSLAM_ID_UNKNOWN};
        assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
        assert_int_equal(lslam3_observe_points(f, 0, &pt, 1), LSLAM_OK); /* one landmark */
        for (int k = 1; k <= 5; k++) {
            assert_int_equal(lslam3_control(f, (int64_t)k * 100000, u), LSLAM_OK);
        }
        if (frozen) {
            assert_int_equal(lslam3_observe_points(f, 500000, NULL, 0), LSLAM_OK); /* frozen now */
            for (int k = 6; k <= 10; k++) {
                assert_int_equal(lslam3_control(f, (int64_t)k * 100000, u), LSLAM_OK);
            }
        }
        const lslam3_particle_t *P0 = &f->particle[0];
        assert_int_equal(P0->n_lm, 1);
        assert_int_equal(P0->n_active, frozen ? 0 : 1);
        /* the prior: the second sighting at the particle's mean pose, slightly off */
        double R[9], x[3], m[3], Pp[3][3], Pt[3][3], Cpt[3][3], Se[3][3], Ce[3][3];
        for (int i = 0; i < 9; i++) R[i] = P0->R[i];
        for (int c = 0; c < 3; c++) x[c] = P0->x[c];
        for (int c = 0; c < 3; c++) {
            for (int d = 0; d < 3; d++) {
                const int a = c < d ? c : d, b = c < d ? d : c;
                Pp[c][d] = P0->P[a * LSLAM3_DENSE_DIM - a * (a - 1) / 2 + (b - a)];
                Se[c][d] = P0->Seta[a == 0 ? b : a + b + 1];
                Ce[c][d] = P0->Cpe[3 * c + d];
                if (frozen) {
                    Pt[c][d] = P0->lm[0].P[a == 0 ? b : a + b + 1];
                    Cpt[c][d] = 0.0;
                    m[c] = P0->lm[0].m[c];
                } else {
                    const int ia = 3 + a, ib = 3 + b;
                    Pt[c][d] = P0->P[ia * LSLAM3_DENSE_DIM - ia * (ia - 1) / 2 + (ib - ia)];
                    const int r = c, q = 3 + d; /* Cov(p_c, theta_d), r < q */
                    Cpt[c][d] = P0->P[r * LSLAM3_DENSE_DIM - r * (r - 1) / 2 + (q - r)];
                    m[c] = P0->x[3 + c];
                }
            }
        }
        double zb[3] = {0.3, 0.1, -0.05};
        /* the body-frame point the filter will see: R^T (m - x) and a little off */
        for (int c = 0; c < 3; c++) {
            double v = 0;
            for (int q = 0; q < 3; q++) v += R[3 * q + c] * (m[q] - x[q]);
            zb[c] += v;
            pt.z[c] = (float)zb[c];
        }
        double z[3], Qw[3][3], Qb[3][3], J[3][3];
        for (int c = 0; c < 3; c++) {
            z[c] = 0;
            for (int q = 0; q < 3; q++) z[c] += R[3 * c + q] * (double)pt.z[q];
        }
        for (int c = 0; c < 3; c++) {
            for (int d = 0; d < 3; d++) {
                const int a = c < d ? c : d, b = c < d ? d : c;
                Qb[c][d] = pt.Q[a == 0 ? b : a + b + 1];
            }
        }
        for (int c = 0; c < 3; c++) {
            for (int d = 0; d < 3; d++) {
                double v = 0;
                for (int a = 0; a < 3; a++)
                    for (int b = 0; b < 3; b++) v += R[3 * c + a] * Qb[a][b] * R[3 * d + b];
                Qw[c][d] = v;
            }
        }
        const double K[3][3] = {{0, -z[2], z[1]}, {z[2], 0, -z[0]}, {-z[1], z[0], 0}};
        for (int c = 0; c < 3; c++) {
            for (int d = 0; d < 3; d++) {
                J[c][d] = K[c][0] * R[d] + K[c][1] * R[3 + d] + K[c][2] * R[6 + d];
            }
        }
        double S[3][3], y[3];
        for (int c = 0; c < 3; c++) {
            y[c] = z[c] - (m[c] - x[c]);
            for (int d = 0; d < 3; d++) {
                double jsj = 0, cj = 0, jc = 0;
                for (int a = 0; a < 3; a++) {
                    cj += Ce[c][a] * J[d][a];
                    jc += J[c][a] * Ce[d][a];
                    for (int b = 0; b < 3; b++) jsj += J[c][a] * Se[a][b] * J[d][b];
                }
                S[c][d] = Pt[c][d] - Cpt[d][c] - Cpt[c][d] + Pp[c][d] + Qw[c][d] + jsj - cj - jc;
            }
        }
        const double det = S[0][0] * (S[1][1] * S[2][2] - S[1][2] * S[2][1]) - S[0][1] * (S[1][0] * S[2][2] - S[1][2] * S[2][0]) +
                           S[0][2] * (S[1][0] * S[2][1] - S[1][1] * S[2][0]);
        double I[3][3];
        for (int c = 0; c < 3; c++) {
            for (int d = 0; d < 3; d++) {
                const int c1 = (d + 1) % 3, c2 = (d + 2) % 3, r1 = (c + 1) % 3, r2 = (c + 2) % 3;
                I[c][d] = (S[c1][r1] * S[c2][r2] - S[c1][r2] * S[c2][r1]) / det;
            }
        }
        double d2 = 0;
        for (int c = 0; c < 3; c++)
            for (int d = 0; d < 3; d++) d2 += y[c] * I[c][d] * y[d];
        const double ll = -0.5 * (d2 + log(det) + 3.0 * log(6.283185307179586));
        double asym = 0;
        for (int c = 0; c < 3; c++)
            for (int d = 0; d < 3; d++) asym = fmax(asym, fabs(Ce[c][d] - Ce[d][c]));
        assert_true(asym > 1e-4); /* Cpe is asymmetric: a transposition would show */
        const int64_t t = frozen ? 1000000 : 500000;
        assert_int_equal(lslam3_observe_points(f, t, &pt, 1), LSLAM_OK);
        assert_true(f->as.n_pair >= 1);
        print_message("  %s landmark: d2 %.5f (reference %.5f), ll %.5f (reference %.5f)\n", frozen ? "frozen" : "active",
                      (double)f->as.pair[0].d2, d2, (double)f->as.pair[0].ll, ll);
        assert_true(fabs((double)f->as.pair[0].d2 - d2) < 2e-4 * d2 + 1e-5);
        assert_true(fabs((double)f->as.pair[0].ll - ll) < 2e-4 * fabs(ll) + 2e-4);
        free(f);
    }
}

/* a new landmark the bounded variant cannot give a slot starts frozen with its marginal: the
 * robot's position covariance at that moment (its robot-explained part, Pdep) plus the
 * sighting's, R Q R^T */
static void a_landmark_started_without_a_slot_keeps_its_marginal(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.n_particles = 1;
    prm.active_slots = 1;
    prm.known_association = 1;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
    const float u[6] = {1.0f, 0.2f, 0.1f, 0, 0, 0};
    for (int k = 0; k <= 5; k++) {
        assert_int_equal(lslam3_control(f, (int64_t)k * 100000, u), LSLAM_OK);
    }
    lslam3_point_t pts[2] = {{{2.0f, 0.5f, 0.1f}, {0.02f, 0.0f, 0.0f, 0.02f, 0.0f, 0.02f}, 1u},
                             {{1.0f, -0.6f, 0.3f}, {0.03f, 0.004f, -0.002f, 0.02f, 0.003f, 0.01f}, 2u}};
    assert_int_equal(lslam3_observe_points(f, 500000, pts, 2), LSLAM_OK);
    const lslam3_particle_t *pt = &f->particle[0];
    assert_int_equal(pt->n_active, 1);
    assert_int_equal(pt->n_lm, 2);
    const lslam3_landmark_t *lm = &pt->lm[1];
    assert_int_equal(lm->slot, LSLAM_NONE);
    /* R Q R^T of the second point at the particle's rotation */
    double Qb[3][3], Qw[3][3];
    for (int c = 0; c < 3; c++)
        for (int d = 0; d < 3; d++) {
            const int a = c < d ? c : d, b = c < d ? d : c;
            Qb[c][d] = pts[1].Q[a == 0 ? b : a + b + 1];
        }
    for (int c = 0; c < 3; c++)
        for (int d = 0; d < 3; d++) {
            double v = 0;
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++) v += (double)pt->R[3 * c + a] * Qb[a][b] * pt->R[3 * d + b];
            Qw[c][d] = v;
        }
    for (int c = 0; c < 3; c++) {
        for (int d = c; d < 3; d++) {
            const int q = c == 0 ? d : c + d + 1;
            const double ppp = pt->P[c * LSLAM3_DENSE_DIM - c * (c - 1) / 2 + (d - c)];
            assert_true(fabs((double)lm->Pdep[q] - ppp) < 1e-6 + 1e-4 * fabs(ppp));
            assert_true(fabs((double)lm->P[q] - ((double)lm->Pdep[q] + Qw[c][d])) < 1e-6);
        }
    }
    assert_true(lm->Pdep[0] > 1e-4f); /* the robot's position is uncertain by then */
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

/* the bounded variant with room for every landmark and a window longer than the drive never
 * freezes: it is the exact filter, bit for bit */
static void bounded_with_room_is_exact(void **state)
{
    (void)state;
    lslam3_filter_t *a = new_filter3();
    lslam3_filter_t *b = new_filter3();
    lslam3_params_t pa, pb;
    ring_params(&pa, LSLAM_FILTER_LSLAM_EXACT);
    ring_params(&pb, LSLAM_FILTER_LSLAM);
    pb.active_slots = LSLAM3_MAX_ACTIVE; /* and the default: no freezing by age */
    assert_int_equal(lslam3_init(a, &pa, k_p0, k_R0, 5), LSLAM_OK);
    assert_int_equal(lslam3_init(b, &pb, k_p0, k_R0, 5), LSLAM_OK);
    ring_drive(a, 250, 0, NULL, NULL);
    ring_drive(b, 250, 0, NULL, NULL);
    assert_int_equal(lslam3_counters(b)->frozen, 0);
    assert_true(lslam3_landmark_count(a, 0) == RING);
    for (uint16_t i = 0; i < pa.n_particles; i++) {
        const lslam3_particle_t *x = &a->particle[i], *y = &b->particle[i];
        assert_int_equal(x->n_lm, y->n_lm);
        assert_memory_equal(x->R, y->R, sizeof(x->R));
        assert_memory_equal(x->x, y->x, sizeof(x->x));
        assert_memory_equal(x->P, y->P, sizeof(x->P));
        assert_true(lslam3_log_weight(a, i) == lslam3_log_weight(b, i));
    }
    free(a);
    free(b);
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
    assert_int_equal(lslam3_observe(f, 100000, obs, some_obs(obs, 5, 0)), LSLAM_OK);
    const lslam3_counters_t *c = lslam3_counters(f);
    assert_int_equal(c->psd_repairs, 0);
    lslam3_particle_t *p0 = &f->particle[0];
    assert_int_not_equal(p0->lm[0].slot, LSLAM_NONE);
    assert_int_equal(p0->lm[3].slot, LSLAM_NONE);
    const size_t a = 3u + 3u * p0->lm[0].slot + 1u; /* landmark 0's y in the dense state */
    p0->P[packed_index(LSLAM3_DENSE_DIM, a, a)] = -1e-9f;
    p0->lm[3].P[3] = -1e-9f;
    assert_int_equal(lslam3_observe(f, 200000, NULL, 0), LSLAM_OK);
    assert_int_equal(c->resamples, 0);
    assert_true(p0->P[packed_index(LSLAM3_DENSE_DIM, a, a)] == 0.0f);
    assert_true(p0->lm[3].P[3] == 0.0f);
    assert_int_equal(c->psd_repairs, 2);
    assert_int_equal(c->numeric_faults, 0);
    /* a frozen landmark's mean overflowed in particle 1: it faults, resampling drops it */
    const uint32_t res0 = c->resamples;
    f->particle[1].lm[4].m[0] = INFINITY;
    assert_int_equal(lslam3_observe(f, 300000, NULL, 0), LSLAM_OK);
    assert_int_equal(c->numeric_faults, 1);
    assert_int_equal(c->resamples, res0 + 1u);
    for (uint16_t i = 0; i < prm.n_particles; i++) {
        for (uint16_t l = 0; l < lslam3_landmark_count(f, i); l++) {
            float m[3], P[6];
            assert_int_equal(lslam3_landmark(f, i, l, m, P, NULL), LSLAM_OK);
            for (int q = 0; q < 3; q++) assert_true(isfinite(m[q]));
        }
    }
    free(f);
}

/* FastSLAM 2.0's pose Gaussian between scans is checked after a scan like the dense filter: a
 * rounding-negative variance (the fuzzer's -1.4e-45, test/fuzz/regressions/ingest3) set to 0
 * and counted, a non-finite entry faulting the particle */
static void fastslam2_pose_gaussian_is_checked(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    ring_params(&prm, LSLAM_FILTER_FASTSLAM2);
    prm.n_particles = 3;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 5), LSLAM_OK);
    const float u[6] = {0.5f, 0.0f, 0.0f, 0, 0, 0};
    assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
    assert_int_equal(lslam3_control(f, 100000, u), LSLAM_OK);
    const lslam3_counters_t *c = lslam3_counters(f);
    lslam3_particle_t *p0 = &f->particle[0];
    const size_t q = 4u * 6u + 4u; /* the rotation deviation's y variance (the full 6 x 6) */
    assert_true(p0->P[q] > 0.0f);
    p0->P[q] = -1.4e-45f;
    assert_int_equal(lslam3_observe(f, 100000, NULL, 0), LSLAM_OK); /* a scan of nothing: the pose stays a Gaussian */
    assert_true(p0->P[q] == 0.0f);
    assert_int_equal(c->psd_repairs, 1);
    assert_int_equal(c->numeric_faults, 0);
    f->particle[1].P[5u * 6u + 5u] = NAN; /* the check reads the variances, O(n) */
    assert_int_equal(lslam3_observe(f, 200000, NULL, 0), LSLAM_OK);
    assert_int_equal(c->numeric_faults, 1);
    free(f);
}

/* standing at the known start pose, more landmarks in view than slots: each scan freezes some
 * and re-enters others. Mapped from a known pose, a landmark is independent of everything else
 * (its robot-explained part is 0), so it re-enters exactly, without the intersection's 1 / w:
 * every variance only shrinks as the same landmarks are seen again (it grew by 20 per re-entry
 * when the intersection ran anyway, and float cancellation then drove one negative) */
static void reentry_from_a_known_pose_does_not_inflate(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    ring_params(&prm, LSLAM_FILTER_LSLAM);
    prm.n_particles = 2;
    prm.active_slots = 3;
    prm.active_window = 1; /* a landmark not seen in a scan is frozen at its end */
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 5), LSLAM_OK);
    lslam3_obs_t a[3], b[3];
    some_obs(a, 3, 0);
    some_obs(b, 3, 3);
    for (uint16_t k = 0; k < 3; k++) b[k].az_rad += 1.0f; /* landmarks 3..5 elsewhere */
    float first[6];
    for (int scan = 0; scan < 12; scan++) {
        assert_int_equal(lslam3_observe(f, 100000 * (scan + 1), scan % 2 ? b : a, 3), LSLAM_OK);
        float m[3], P[6];
        assert_int_equal(lslam3_landmark(f, 0, 0, m, P, NULL), LSLAM_OK);
        if (scan == 0) {
            memcpy(first, P, sizeof(P));
        }
        for (int q = 0; q < 6; q += 3) assert_true(P[q] <= first[q] * (1.0f + 1e-5f));
        assert_true(P[5] <= first[5] * (1.0f + 1e-5f));
    }
    const lslam3_counters_t *c = lslam3_counters(f);
    assert_true(c->reentered >= 20u); /* 3 per particle and scan after the first two */
    assert_int_equal(c->psd_repairs, 0);
    float m[3], P[6];
    assert_int_equal(lslam3_landmark(f, 0, 0, m, P, NULL), LSLAM_OK);
    assert_true(P[0] < 0.5f * first[0]); /* seen 6 times: its variance about a sixth */
    free(f);
}

/* freezing keeps a landmark's mean and marginal covariance exactly (scans without observations:
 * nothing else moves them), a frozen landmark stays as it is while unseen, and re-enters when
 * seen again */
static void freezing_keeps_the_marginal(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    ring_params(&prm, LSLAM_FILTER_LSLAM);
    prm.n_particles = 1;
    prm.active_window = 3;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 5), LSLAM_OK);
    lslam3_obs_t obs[8];
    const float u[6] = {0.5f, 0.0f, 0.0f, 0, 0, 0};
    assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
    assert_int_equal(lslam3_observe(f, 100000, obs, some_obs(obs, 5, 0)), LSLAM_OK);
    assert_int_equal(lslam3_observe(f, 200000, obs, some_obs(obs, 3, 5)), LSLAM_OK); /* 5..7 */
    float m0[5][3], P0[5][6];
    for (uint16_t l = 0; l < 5; l++) assert_int_equal(lslam3_landmark(f, 0, l, m0[l], P0[l], NULL), LSLAM_OK);
    assert_int_equal(lslam3_active_count(f, 0), 8);
    /* scans 3 and 4 without observations: 0..4 unseen for 3 scans at the end of scan 4 */
    assert_int_equal(lslam3_observe(f, 300000, NULL, 0), LSLAM_OK);
    assert_int_equal(lslam3_active_count(f, 0), 8);
    assert_int_equal(lslam3_observe(f, 400000, NULL, 0), LSLAM_OK);
    assert_int_equal(lslam3_active_count(f, 0), 3);
    assert_int_equal(lslam3_counters(f)->frozen, 5);
    for (int rep = 0; rep < 2; rep++) {
        for (uint16_t l = 0; l < 5; l++) {
            float m[3], P[6];
            uint32_t id;
            assert_int_equal(lslam3_landmark(f, 0, l, m, P, &id), LSLAM_OK);
            assert_int_equal(id, l);
            assert_memory_equal(m, m0[l], sizeof(m));
            assert_memory_equal(P, P0[l], sizeof(P));
        }
        /* 5..7 seen again: updates in the dense filter leave the frozen ones as they are */
        assert_int_equal(lslam3_observe(f, 500000 + 100000 * rep, obs, some_obs(obs, 3, 5)), LSLAM_OK);
    }
    assert_int_equal(lslam3_counters(f)->reentered, 0);
    assert_int_equal(lslam3_observe(f, 800000, obs, some_obs(obs, 5, 0)), LSLAM_OK);
    assert_int_equal(lslam3_counters(f)->reentered, 5);
    assert_int_equal(lslam3_active_count(f, 0), 8);
    assert_int_equal(lslam3_landmark_count(f, 0), 8);
    free(f);
}

/* Sylvester: the packed 3x3 A - B is positive semi-definite (within tol of the scale) */
static int dominates(const float A[6], const float B[6], float tol)
{
    double D[6];
    for (int i = 0; i < 6; i++) D[i] = (double)A[i] - (double)B[i];
    const double s = tol * ((double)B[0] + B[3] + B[5]);
    const double m1 = D[0], m2 = D[0] * D[3] - D[1] * D[1];
    const double m3 = D[0] * (D[3] * D[5] - D[4] * D[4]) - D[1] * (D[1] * D[5] - D[4] * D[2]) +
                      D[2] * (D[1] * D[4] - D[3] * D[2]);
    return m1 >= -s && D[3] >= -s && D[5] >= -s && m2 >= -s * s && m3 >= -s * s * s;
}

/* soundness: on the same (given) rotations the bounded filter's covariances - the robot's and
 * every landmark's - never fall below the exact filter's, however often its landmarks are frozen
 * and re-entered: covariance intersection bounds the correlations it drops */
static void reentry_is_conservative(void **state)
{
    (void)state;
    for (int split = 0; split <= 1; split++) {
        lslam3_filter_t *a = new_filter3();
        lslam3_filter_t *b = new_filter3();
        lslam3_params_t pa, pb;
        ring_params(&pa, LSLAM_FILTER_LSLAM_EXACT);
        ring_params(&pb, LSLAM_FILTER_LSLAM);
        pa.n_particles = pb.n_particles = 1;
        pb.active_window = 2;
        pb.active_slots = 6;
        pb.ci_split = (uint8_t)split;
        /* the rigid body: velocity noise on every axis, the robot's covariance full rank (the
         * airplane's, along its heading only, stays singular on a level circle) */
        pa.motion = pb.motion = LSLAM3_MOTION_RIGID;
        assert_int_equal(lslam3_init(a, &pa, k_p0, k_R0, 5), LSLAM_OK);
        assert_int_equal(lslam3_init(b, &pb, k_p0, k_R0, 5), LSLAM_OK);
        ring_drive(a, 400, 1, NULL, NULL);
        ring_drive(b, 400, 1, NULL, NULL);
        assert_true(lslam3_counters(b)->reentered > 20);
        float Pa[6], Pb[6];
        assert_int_equal(lslam3_particle(a, 0, NULL, Pa, NULL), LSLAM_OK);
        assert_int_equal(lslam3_particle(b, 0, NULL, Pb, NULL), LSLAM_OK);
        print_message("  split %d: robot variance x %.3g (exact %.3g)\n", split, (double)Pb[0], (double)Pa[0]);
        assert_true(dominates(Pb, Pa, 1e-4f));
        for (uint16_t l = 0; l < RING; l++) {
            assert_int_equal(lslam3_landmark(a, 0, l, NULL, Pa, NULL), LSLAM_OK);
            assert_int_equal(lslam3_landmark(b, 0, l, NULL, Pb, NULL), LSLAM_OK);
            assert_true(dominates(Pb, Pa, 1e-4f));
        }
        free(a);
        free(b);
    }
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
    assert_int_equal(lslam3_observe(f, 0, o, 2), LSLAM_OK);
    assert_int_equal(lslam3_landmark_count(f, 0), 2);
    uint32_t id0, id1;
    lslam3_landmark(f, 0, 0, NULL, NULL, &id0);
    lslam3_landmark(f, 0, 1, NULL, NULL, &id1);
    assert_true(id0 == LSLAM_ID_UNKNOWN && id1 == 1u);
    /* marker 1 again, far from the id-less landmark: it updates its own */
    float m0[3], m1[3];
    lslam3_landmark(f, 0, 0, m0, NULL, NULL);
    assert_int_equal(lslam3_observe(f, 100000, &o[1], 1), LSLAM_OK);
    float m0b[3];
    lslam3_landmark(f, 0, 0, m0b, NULL, NULL);
    lslam3_landmark(f, 0, 1, m1, NULL, NULL);
    assert_memory_equal(m0, m0b, sizeof(m0));
    assert_int_equal(lslam3_counters(f)->updates, 1);
    /* id 9 twice in the scan that starts it: one landmark, the second observation ignored */
    lslam3_obs_t d[2] = {{3.0f, -0.5f, 0.2f, 9u}, {3.1f, -0.52f, 0.21f, 9u}};
    assert_int_equal(lslam3_observe(f, 200000, d, 2), LSLAM_OK);
    assert_int_equal(lslam3_landmark_count(f, 0), 3);
    assert_int_equal(lslam3_counters(f)->ignored, 1);
    free(f);
}

/* the rotation vector of R0^T R (small angles) */
/* the inverse of a 3x3 matrix in double (its adjugate over its determinant) */
static void inv3(double A[3][3], double Ai[3][3])
{
    const double det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) - A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                       A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            const int a1 = (a + 1) % 3, a2 = (a + 2) % 3, b1 = (b + 1) % 3, b2 = (b + 2) % 3;
            Ai[b][a] = (A[a1][b1] * A[a2][b2] - A[a1][b2] * A[a2][b1]) / det;
        }
}

static void rot_dev(const float R[9], float w[3])
{
    /* R0 = I: the skew part of R */
    w[0] = 0.5f * (R[7] - R[5]);
    w[1] = 0.5f * (R[2] - R[6]);
    w[2] = 0.5f * (R[3] - R[1]);
}

/* rigid body at rest with rate noise: each particle's rotation deviation is a sum of n
 * independent body rotations dt sigma_w N(0, I), to first order N(0, n dt^2 sigma_w^2 I) per axis;
 * 100 particles x 3 seeds, the sample variances within 15 % (sampling error 8 %) */
static void rotations_spread_as_the_rate_noise(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.rotation_proposal = 0; /* the rates drawn from the motion model at every control */
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.n_particles = 100;
    prm.sigma_w_rps[0] = 0.02f;
    prm.sigma_w_rps[1] = 0.04f;
    prm.sigma_w_rps[2] = 0.03f;
    const float u[6] = {0};
    const int steps = 50;
    const float dt = 0.1f;
    double var[3] = {0, 0, 0};
    for (uint64_t seed = 1; seed <= 3; seed++) {
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, seed), LSLAM_OK);
        for (int k = 0; k <= steps; k++) {
            assert_int_equal(lslam3_control(f, (int64_t)((double)k * dt * 1e6 + 0.5), u), LSLAM_OK);
        }
        for (uint16_t i = 0; i < prm.n_particles; i++) {
            float R[9], w[3];
            assert_int_equal(lslam3_particle(f, i, NULL, NULL, R), LSLAM_OK);
            rot_dev(R, w);
            for (int c = 0; c < 3; c++) var[c] += (double)w[c] * w[c] / (3.0 * prm.n_particles);
        }
    }
    for (int c = 0; c < 3; c++) {
        const double want = steps * (double)dt * dt * prm.sigma_w_rps[c] * prm.sigma_w_rps[c];
        print_message("  axis %d: rotation variance %.3e, expected %.3e\n", c, var[c], want);
        assert_true(fabs(var[c] / want - 1.0) < 0.15);
    }
    /* and the position did not move (at rest, no velocity noise in the mean) */
    float p[3];
    assert_int_equal(lslam3_particle(f, 7, p, NULL, NULL), LSLAM_OK);
    assert_true(p[0] == k_p0[0] && p[1] == k_p0[1] && p[2] == k_p0[2]);
    free(f);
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
        assert_int_equal(lslam3_observe(f, t, obs, some_obs(obs, 8, 0)), LSLAM_OK);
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
    free(f);
}

/* FastSLAM 1.0 draws the translation from the same N(dt Rm v, Q) L-SLAM keeps in its filter: the
 * particles' positions spread as n dt^2 sigma_v^2 per body axis, the mean follows the velocity,
 * and no position covariance is kept (the pose is sampled) */
static void fastslam_draws_the_translation(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.kind = LSLAM_FILTER_FASTSLAM1;
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.n_particles = 100;
    prm.sigma_w_rps[0] = prm.sigma_w_rps[1] = prm.sigma_w_rps[2] = 0.0f;
    prm.sigma_v_mps[0] = 0.1f;
    prm.sigma_v_mps[1] = 0.2f;
    prm.sigma_v_mps[2] = 0.3f;
    const float u[6] = {0.5f, 0, 0, 0, 0, 0};
    const int steps = 50;
    const float dt = 0.1f;
    double var[3] = {0, 0, 0}, mean[3] = {0, 0, 0};
    for (uint64_t seed = 1; seed <= 4; seed++) {
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, seed), LSLAM_OK);
        for (int k = 0; k <= steps; k++) assert_int_equal(lslam3_control(f, (int64_t)k * 100000, u), LSLAM_OK);
        for (uint16_t i = 0; i < prm.n_particles; i++) {
            float p[3], P[6];
            assert_int_equal(lslam3_particle(f, i, p, P, NULL), LSLAM_OK);
            for (int c = 0; c < 6; c++) assert_true(P[c] == 0.0f);
            const double want[3] = {k_p0[0] + steps * dt * 0.5, k_p0[1], k_p0[2]};
            for (int c = 0; c < 3; c++) {
                const double e = p[c] - want[c];
                var[c] += e * e / (4.0 * prm.n_particles);
                mean[c] += e / (4.0 * prm.n_particles);
            }
        }
    }
    for (int c = 0; c < 3; c++) {
        const double want = steps * (double)dt * dt * prm.sigma_v_mps[c] * prm.sigma_v_mps[c];
        print_message("  axis %d: position variance %.3e (expected %.3e), mean offset %.2e\n", c, var[c], want, mean[c]);
        assert_true(fabs(var[c] / want - 1.0) < 0.15);
        assert_true(fabs(mean[c]) < 3.0 * sqrt(want / 400.0));
    }
    free(f);
}

/* FastSLAM 1.0's landmark EKFs with a known pose (no noise at all: every particle on the dead
 * reckoning) and point observations (linear): each landmark's mean and covariance are the
 * information-weighted combination of its sightings p_k + R_k z_k with covariances
 * R_k Q_k R_k^T, in closed form, and the log weight the sum of the innovations' densities */
static void fastslam_landmarks_are_the_linear_posterior(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.kind = LSLAM_FILTER_FASTSLAM1;
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.n_particles = 1;
    prm.known_association = 1;
    for (int c = 0; c < 3; c++) prm.sigma_v_mps[c] = prm.sigma_w_rps[c] = 0.0f;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 1), LSLAM_OK);
    const float lm[2][3] = {{4.0f, 3.0f, 3.5f}, {3.0f, 0.5f, 2.0f}};
    float p[3], R[9];
    const float u[6] = {0.3f, 0.05f, 0.0f, 0.1f, -0.05f, 0.2f};
    double info[2][3][3] = {{{0}}}, ivec[2][3] = {{0}};
    for (int k = 0; k < 30; k++) {
        const int64_t t = (int64_t)k * 100000;
        assert_int_equal(lslam3_control(f, t, u), LSLAM_OK);
        assert_int_equal(lslam3_particle(f, 0, p, NULL, R), LSLAM_OK); /* the pose: noise-free, known */
        lslam3_point_t pts[2];
        for (int j = 0; j < 2; j++) {
            const float dw[3] = {lm[j][0] - p[0], lm[j][1] - p[1], lm[j][2] - p[2]};
            for (int i = 0; i < 3; i++) pts[j].z[i] = R[i] * dw[0] + R[3 + i] * dw[1] + R[6 + i] * dw[2] +
                                                     0.05f * sinf((float)(7 * k + 3 * i + j));
            const float Q[6] = {0.01f + 0.002f * (float)j, 0.001f, -0.002f, 0.02f, 0.003f, 0.015f};
            memcpy(pts[j].Q, Q, sizeof(Q));
            pts[j].id = (uint32_t)j;
            /* the sighting in the world: w = p + R z, covariance R Q R^T; its information */
            double Rw[3][3], Qb[3][3] = {{Q[0], Q[1], Q[2]}, {Q[1], Q[3], Q[4]}, {Q[2], Q[4], Q[5]}}, W[3][3], w[3];
            for (int a = 0; a < 3; a++) {
                w[a] = p[a];
                for (int b = 0; b < 3; b++) w[a] += (double)R[3 * a + b] * pts[j].z[b];
            }
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++) {
                    Rw[a][b] = 0;
                    for (int c = 0; c < 3; c++)
                        for (int d = 0; d < 3; d++) Rw[a][b] += (double)R[3 * a + c] * Qb[c][d] * R[3 * b + d];
                }
            inv3(Rw, W);
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++) {
                    info[j][a][b] += W[a][b];
                    ivec[j][a] += W[a][b] * w[b];
                }
        }
        assert_int_equal(lslam3_observe_points(f, t, pts, 2), LSLAM_OK);
    }
    for (int j = 0; j < 2; j++) {
        /* closed form: P = (sum W)^-1, m = P sum W w */
        double (*I)[3] = info[j], C[3][3];
        inv3(I, C);
        float m[3], P[6];
        uint32_t id;
        assert_int_equal(lslam3_landmark(f, 0, (uint16_t)j, m, P, &id), LSLAM_OK);
        assert_int_equal(id, (uint32_t)j);
        const float Pw[6] = {(float)C[0][0], (float)C[0][1], (float)C[0][2], (float)C[1][1], (float)C[1][2], (float)C[2][2]};
        for (int a = 0; a < 3; a++) {
            double mm = 0;
            for (int b = 0; b < 3; b++) mm += C[a][b] * ivec[j][b];
            assert_true(fabs(m[a] - mm) < 2e-4);
        }
        for (int q = 0; q < 6; q++) assert_true(fabsf(P[q] - Pw[q]) < 1e-3f * (fabsf(Pw[q]) + 1e-3f));
    }
    assert_int_equal(lslam3_counters(f)->updates, 58);
    free(f);
}

/* FastSLAM 2.0's proposal is the pose's Kalman posterior given the scan, and the pose is drawn
 * from it: a landmark mapped from the start, then a drive with velocity noise only (rotation
 * known) and one sighting of it (a body point: linear) - every particle has the same predicted
 * Gaussian, so the drawn positions must have the posterior's mean and covariance, computed here
 * in closed form: Sigma' = (Sigma^-1 + R W R^T)^-1 with W = (R^T P_l R + Q)^-1 */
static void fastslam2_draws_from_the_posterior(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.kind = LSLAM_FILTER_FASTSLAM2;
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.n_particles = 100;
    prm.known_association = 1;
    prm.resample_ess_frac = 0.0f; /* keep every draw */
    for (int c = 0; c < 3; c++) prm.sigma_w_rps[c] = 0.0f;
    prm.sigma_v_mps[0] = 0.15f;
    prm.sigma_v_mps[1] = 0.1f;
    prm.sigma_v_mps[2] = 0.05f;
    const float u[6] = {0.5f, 0, 0, 0, 0, 0};
    const float Q[6] = {0.02f, 0.002f, 0.0f, 0.03f, -0.001f, 0.025f};
    const float lm[3] = {4.0f, 3.0f, 3.5f};
    double sum[3] = {0}, sum2[3][3] = {{0}};
    double mu[3] = {0}, Sp[3][3] = {{0}};
    const int runs = 20;
    for (int seed = 1; seed <= runs; seed++) {
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, (uint64_t)seed), LSLAM_OK);
        assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
        lslam3_point_t pt;
        for (int i = 0; i < 3; i++) pt.z[i] = lm[i] - k_p0[i]; /* R = I */
        memcpy(pt.Q, Q, sizeof(Q));
        pt.id = 1;
        assert_int_equal(lslam3_observe_points(f, 0, &pt, 1), LSLAM_OK);
        /* 20 steps of 0.1 s at 0.5 m/s along x, then the sighting from the true position */
        assert_int_equal(lslam3_control(f, 2000000, u), LSLAM_OK);
        float pm[3], Pp[6];
        assert_int_equal(lslam3_particle(f, 0, pm, Pp, NULL), LSLAM_OK);
        const double truth[3] = {k_p0[0] + 1.0 + 0.1, k_p0[1] - 0.05, k_p0[2] + 0.02};
        for (int i = 0; i < 3; i++) pt.z[i] = (float)(lm[i] - truth[i]);
        /* the closed form (double): prior N(pm, Sg), z = theta - p with theta ~ N(lm, Q) (the
         * landmark as mapped from the known start: P_l = Q), noise Q: z - (lm - p) ~ N(0, Sg + 2Q) */
        double Sg[3][3] = {{Pp[0], Pp[1], Pp[2]}, {Pp[1], Pp[3], Pp[4]}, {Pp[2], Pp[4], Pp[5]}};
        double T[3][3], Ti[3][3];
        const double Qd[3][3] = {{Q[0], Q[1], Q[2]}, {Q[1], Q[3], Q[4]}, {Q[2], Q[4], Q[5]}};
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) T[a][b] = Sg[a][b] + 2.0 * Qd[a][b];
        inv3(T, Ti);
        /* p | z: mean pm + Sg (-1)... with h(p) = lm - p: K = -Sg T^-1, mean = pm - K... */
        double y[3];
        for (int a = 0; a < 3; a++) y[a] = pt.z[a] - (lm[a] - pm[a]);
        for (int a = 0; a < 3; a++) {
            double d = 0;
            for (int b = 0; b < 3; b++)
                for (int c = 0; c < 3; c++) d += Sg[a][b] * Ti[b][c] * y[c];
            mu[a] = pm[a] - d;
            for (int b = 0; b < 3; b++) {
                double v = Sg[a][b];
                for (int c = 0; c < 3; c++)
                    for (int e = 0; e < 3; e++) v -= Sg[a][c] * Ti[c][e] * Sg[e][b];
                Sp[a][b] = v;
            }
        }
        assert_int_equal(lslam3_observe_points(f, 2000000, &pt, 1), LSLAM_OK);
        for (uint16_t i = 0; i < prm.n_particles; i++) {
            float p[3], P[6];
            assert_int_equal(lslam3_particle(f, i, p, P, NULL), LSLAM_OK);
            assert_true(P[0] == 0.0f && P[3] == 0.0f && P[5] == 0.0f); /* drawn: no Gaussian left */
            for (int a = 0; a < 3; a++) {
                sum[a] += p[a] - mu[a];
                for (int b = 0; b < 3; b++) sum2[a][b] += (p[a] - mu[a]) * (p[b] - mu[b]);
            }
        }
    }
    const double N = (double)runs * prm.n_particles;
    for (int a = 0; a < 3; a++) {
        const double m = sum[a] / N;
        print_message("  axis %d: drawn mean - posterior %.2e (sd %.2e), variance %.3e (posterior %.3e)\n", a, m,
                      sqrt(Sp[a][a]), sum2[a][a] / N, Sp[a][a]);
    }
    for (int a = 0; a < 3; a++) {
        assert_true(fabs(sum[a] / N) < 4.0 * sqrt(Sp[a][a] / N));
        assert_true(fabs(sum2[a][a] / N / Sp[a][a] - 1.0) < 0.1);
    }
    assert_true(fabs(sum2[0][1] / N - Sp[0][1]) < 0.2 * sqrt(Sp[0][0] * Sp[1][1]));
    free(f);
}

/* L-SLAM's rotation proposal is the rotation deviation's posterior given the scan, and the
 * rotation is drawn from it: a landmark mapped from the start, the vehicle then turning on the
 * spot with rate noise only (position known), one sighting of the landmark (a body point): every
 * particle has the same predicted Gaussian (rotation mean from the measured rates, deviation
 * N(0, Seta)); the drawn rotations' deviations eta = log(R^T R_i) must have the posterior's mean
 * and covariance, in closed form: z - (m - p) = J eta + e, J = [z]x R, e ~ N(0, P_l + R Q R^T);
 * and each particle's landmark is the linear posterior given its drawn eta. Both orders of the
 * draw (densekf.h): a one-landmark state takes the augmented one, a state with 12 more landmarks
 * (mapped from the known start, so independent of the rest) the deviation drawn first */
static void proposal_draws(int extra)
{
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.rotation_proposal = 1;
    prm.n_particles = 100;
    prm.known_association = 1;
    prm.resample_ess_frac = 0.0f;
    for (int c = 0; c < 3; c++) prm.sigma_v_mps[c] = 0.0f;
    prm.sigma_w_rps[0] = 0.03f;
    prm.sigma_w_rps[1] = 0.05f;
    prm.sigma_w_rps[2] = 0.04f;
    const float u[6] = {0, 0, 0, 0.02f, 0.0f, 0.3f};
    const float Q[6] = {0.002f, 0.0002f, 0.0f, 0.003f, -0.0001f, 0.0025f};
    const float lm[3] = {k_p0[0] + 4.0f, k_p0[1] + 1.0f, k_p0[2] + 0.5f};
    double sum[3] = {0}, sum2[3][3] = {{0}}, mu[3] = {0}, Sp[3][3] = {{0}}, worst_lm = 0, worst_new = 0;
    const int runs = 20;
    uint32_t first = 0;
    for (int seed = 1; seed <= runs; seed++) {
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, (uint64_t)seed), LSLAM_OK);
        assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
        lslam3_point_t pt;
        for (int i = 0; i < 3; i++) pt.z[i] = lm[i] - k_p0[i];
        memcpy(pt.Q, Q, sizeof(Q));
        pt.id = 1;
        /* the extra landmarks, mapped from the known start too, are independent of the one seen
         * later and of the rotation: they only make the state larger */
        lslam3_point_t start[13];
        start[0] = pt;
        for (int j = 1; j <= extra; j++) {
            start[j] = pt;
            start[j].z[0] += 2.0f * (float)j;
            start[j].z[1] -= 1.5f * (float)(j % 3);
            start[j].id = (uint32_t)(1 + j);
        }
        assert_int_equal(lslam3_observe_points(f, 0, start, (uint16_t)(1 + extra)), LSLAM_OK);
        const uint32_t first0 = f->cnt.eta_first;
        assert_int_equal(lslam3_control(f, 1000000, u), LSLAM_OK); /* 1 s turning on the spot */
        const lslam3_particle_t *p0 = &f->particle[0];
        float R[9];
        memcpy(R, p0->R, sizeof(R));
        double Se[3][3];
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) Se[a][b] = p0->Seta[a <= b ? (a == 0 ? b : a + b + 1) : (b == 0 ? a : a + b + 1)];
        /* the sighting: the landmark seen from a rotation turned by a fixed deviation */
        const float dev[3] = {0.05f, -0.08f, 0.1f};
        float Rt[9];
        memcpy(Rt, R, sizeof(Rt));
        lslam_r3_rotate_body(Rt, dev);
        const float dw[3] = {lm[0] - k_p0[0], lm[1] - k_p0[1], lm[2] - k_p0[2]};
        for (int i = 0; i < 3; i++) pt.z[i] = Rt[i] * dw[0] + Rt[3 + i] * dw[1] + Rt[6 + i] * dw[2];
        /* closed form, double: zw = R z, J = [zw]x R, T = P_l + R Q R^T (P_l = Q from the start) */
        double zw[3], Rd[3][3], Qd[3][3] = {{Q[0], Q[1], Q[2]}, {Q[1], Q[3], Q[4]}, {Q[2], Q[4], Q[5]}};
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) Rd[a][b] = R[3 * a + b];
        for (int a = 0; a < 3; a++) zw[a] = Rd[a][0] * pt.z[0] + Rd[a][1] * pt.z[1] + Rd[a][2] * pt.z[2];
        const double Kx[3][3] = {{0, -zw[2], zw[1]}, {zw[2], 0, -zw[0]}, {-zw[1], zw[0], 0}};
        double J[3][3], T[3][3];
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) {
                J[a][b] = Kx[a][0] * Rd[0][b] + Kx[a][1] * Rd[1][b] + Kx[a][2] * Rd[2][b];
                double v = Qd[a][b];
                for (int c = 0; c < 3; c++)
                    for (int d = 0; d < 3; d++) v += Rd[a][c] * Qd[c][d] * Rd[b][d];
                T[a][b] = v;
            }
        double Ti[3][3];
        inv3(T, Ti);
        /* G = J Se J^T + T; gain Kg = Se J^T G^-1 */
        double G[3][3], SJ[3][3], Gi[3][3];
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) {
                SJ[a][b] = 0;
                for (int c = 0; c < 3; c++) SJ[a][b] += Se[a][c] * J[b][c];
            }
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) {
                G[a][b] = T[a][b];
                for (int c = 0; c < 3; c++) G[a][b] += J[a][c] * SJ[c][b];
            }
        inv3(G, Gi);
        double y[3];
        for (int a = 0; a < 3; a++) y[a] = zw[a] - (lm[a] - k_p0[a]);
        for (int a = 0; a < 3; a++) {
            mu[a] = 0;
            for (int b = 0; b < 3; b++)
                for (int c = 0; c < 3; c++) mu[a] += SJ[a][b] * Gi[b][c] * y[c];
            for (int b = 0; b < 3; b++) {
                double v = Se[a][b];
                for (int c = 0; c < 3; c++)
                    for (int d = 0; d < 3; d++) v -= SJ[a][c] * Gi[c][d] * SJ[b][d];
                Sp[a][b] = v;
            }
        }
        /* with a new landmark in the same scan: it does not inform the rotation, and it is
         * mapped at each particle's drawn rotation, p + R_i z */
        lslam3_point_t two[2] = {pt, pt};
        const float znew[3] = {1.5f, -2.0f, 0.7f};
        memcpy(two[1].z, znew, sizeof(znew));
        two[1].id = 99u;
        assert_int_equal(lslam3_observe_points(f, 1000000, two, 2), LSLAM_OK);
        first += f->cnt.eta_first - first0;
        for (uint16_t i = 0; i < prm.n_particles; i++) {
            float Ri[9], w[3];
            float pi[3];
            assert_int_equal(lslam3_particle(f, i, pi, NULL, Ri), LSLAM_OK);
            float mnew[3];
            uint32_t idn = 0;
            assert_int_equal(lslam3_landmark(f, i, (uint16_t)(lslam3_landmark_count(f, i) - 1u), mnew, NULL, &idn), LSLAM_OK);
            assert_int_equal(idn, 99u);
            for (int a = 0; a < 3; a++) {
                const double want = pi[a] + Ri[3 * a] * znew[0] + Ri[3 * a + 1] * znew[1] + Ri[3 * a + 2] * znew[2];
                worst_new = fmax(worst_new, fabs(mnew[a] - want));
            }
            /* eta = log(R^T Ri): R^T Ri in the body frame */
            float M[9];
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++) M[3 * a + b] = R[a] * Ri[b] + R[3 + a] * Ri[3 + b] + R[6 + a] * Ri[6 + b];
            rot_dev(M, w);
            for (int a = 0; a < 3; a++) {
                sum[a] += w[a] - mu[a];
                for (int b = 0; b < 3; b++) sum2[a][b] += (w[a] - mu[a]) * (w[b] - mu[b]);
            }
            /* the landmark updated given the drawn deviation: theta - p = zw - J eta + e,
             * theta ~ N(m, P_l): m + P_l (P_l + R Q R^T)^-1 (zw - J eta - (m - p)) */
            float mi[3], Pi[6];
            uint32_t id = 0;
            assert_int_equal(lslam3_landmark(f, i, 0, mi, Pi, &id), LSLAM_OK);
            assert_int_equal(id, 1u);
            /* the drawn deviation exactly (the log map; rot_dev is its first order) */
            const double ct = fmin(1.0, fmax(-1.0, 0.5 * ((double)M[0] + M[4] + M[8] - 1.0)));
            const double th = acos(ct), sc = th < 1e-6 ? 1.0 : th / sin(th);
            const double we[3] = {sc * 0.5 * ((double)M[7] - M[5]), sc * 0.5 * ((double)M[2] - M[6]),
                                  sc * 0.5 * ((double)M[3] - M[1])};
            double r[3], TiR[3];
            for (int a = 0; a < 3; a++) {
                r[a] = zw[a] - (lm[a] - k_p0[a]);
                for (int b = 0; b < 3; b++) r[a] -= J[a][b] * we[b];
            }
            for (int a = 0; a < 3; a++) {
                TiR[a] = 0;
                for (int b = 0; b < 3; b++) TiR[a] += Ti[a][b] * r[b];
            }
            for (int a = 0; a < 3; a++) {
                double want = lm[a];
                for (int b = 0; b < 3; b++) want += Qd[a][b] * TiR[b];
                worst_lm = fmax(worst_lm, fabs(mi[a] - want));
            }
        }
    }
    print_message("  landmark mean against its posterior given the drawn deviation: worst %.2e m; a new one "
                  "against p + R_i z: %.2e m\n", worst_lm, worst_new);
    assert_true(worst_lm < 1e-5);
    assert_true(worst_new < 1e-5);
    const double N = (double)runs * prm.n_particles;
    for (int a = 0; a < 3; a++) {
        print_message("  axis %d: drawn mean - posterior %.2e (posterior sd %.2e), variance %.3e (posterior %.3e)\n", a,
                      sum[a] / N, sqrt(Sp[a][a]), sum2[a][a] / N, Sp[a][a]);
    }
    for (int a = 0; a < 3; a++) {
        assert_true(fabs(sum[a] / N) < 4.0 * sqrt(Sp[a][a] / N) + 1e-3);
        assert_true(fabs(sum2[a][a] / N / Sp[a][a] - 1.0) < 0.1);
    }
    /* the order of the draw (densekf.h): with one landmark the state augmented with the deviation
     * is the cheaper, with 13 the deviation drawn first from the stacked innovation */
    assert_int_equal(first, extra == 0 ? 0u : (uint32_t)(runs * prm.n_particles));
    free(f);
}

static void rotation_proposal_draws_from_the_posterior(void **state)
{
    (void)state;
    proposal_draws(0);
}

static void rotation_proposal_drawn_first_is_the_posterior(void **state)
{
    (void)state;
    proposal_draws(12);
}

/* max_updates (6-DoF, the shared association tail): of a scan's matched observations each
 * particle updates with the likeliest max_updates; the rest stay matched (no duplicate landmark),
 * do not update, and are counted in capped; a value beyond LSLAM3_MAX_OBS is refused. For every
 * variant; FastSLAM 1.0's independent landmark filters move exactly the updated ones */
static void max_updates_bounds_the_updates(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    const uint32_t variants[4] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_EXACT, LSLAM_FILTER_FASTSLAM1, LSLAM_FILTER_FASTSLAM2};
    const float lm[5][3] = {{3, 1, 0.5f}, {2.5f, -1, 0.2f}, {3.5f, 0.5f, -0.6f}, {2, 1.5f, 1}, {3, -1.5f, -0.3f}};
    for (int v = 0; v < 4; v++) {
        lslam3_params_t prm;
        lslam3_params_default(&prm);
        prm.kind = variants[v];
        prm.motion = LSLAM3_MOTION_RIGID;
        prm.n_particles = 3;
        prm.max_updates = 2;
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 9), LSLAM_OK);
        lslam3_point_t pts[5];
        for (int j = 0; j < 5; j++) {
            for (int c = 0; c < 3; c++) pts[j].z[c] = lm[j][c] - k_p0[c];
            const float Q[6] = {0.002f, 0.0f, 0.0f, 0.002f, 0.0f, 0.002f};
            memcpy(pts[j].Q, Q, sizeof(Q));
            pts[j].id = LSLAM_ID_UNKNOWN;
        }
        const float u[6] = {0, 0, 0, 0, 0, 0};
        assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
        assert_int_equal(lslam3_observe_points(f, 0, pts, 5), LSLAM_OK);
        float before[3][5][3];
        for (uint16_t i = 0; i < 3; i++) {
            assert_int_equal(lslam3_landmark_count(f, i), 5);
            for (uint16_t j = 0; j < 5; j++) assert_int_equal(lslam3_landmark(f, i, j, before[i][j], NULL, NULL), LSLAM_OK);
        }
        for (int j = 0; j < 5; j++) pts[j].z[j % 3] += 0.01f * (float)(j + 1); /* residuals */
        const uint32_t updates0 = f->cnt.updates;
        assert_int_equal(lslam3_control(f, 100000, u), LSLAM_OK);
        assert_int_equal(lslam3_observe_points(f, 100000, pts, 5), LSLAM_OK);
        assert_int_equal(f->cnt.capped, 3u * 3u);
        assert_int_equal(f->cnt.updates - updates0, 3u * 2u);
        for (uint16_t i = 0; i < 3; i++) {
            assert_int_equal(lslam3_landmark_count(f, i), 5); /* no duplicates of the unused ones */
            int moved = 0;
            for (uint16_t j = 0; j < 5; j++) {
                float m[3];
                assert_int_equal(lslam3_landmark(f, i, j, m, NULL, NULL), LSLAM_OK);
                moved += m[0] != before[i][j][0] || m[1] != before[i][j][1] || m[2] != before[i][j][2];
            }
            if (variants[v] == LSLAM_FILTER_FASTSLAM1) {
                assert_int_equal(moved, 2);
            } else {
                assert_true(moved >= 2);
            }
        }
        prm.max_updates = LSLAM3_MAX_OBS + 1;
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 9), LSLAM_ERR_CONFIG);
    }
    free(f);
}


/* the particles choosing landmark A among the 100 after a scan of one point between two
 * landmarks A and B 1 m apart, the robot's position uncertain by about 0.5 m along their line
 * (both within the gate of every particle); seeds 1..10. mode 0: A and B in the dense filter,
 * mapped from the known start; 1: the same frozen (independent of the robot); 2: mapped a
 * quarter second into the drive (correlated with the robot), then frozen */
static int choosing_a(uint8_t sampled, uint8_t known, int mode, double *sd_y)
{
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.n_particles = 100;
    prm.known_association = known;
    prm.sampled_association = sampled;
    prm.rotation_proposal = 0;
    prm.resample_ess_frac = 0.0f;
    prm.sigma_v_mps[0] = prm.sigma_v_mps[2] = 0.01f;
    prm.sigma_v_mps[1] = 0.5f;
    prm.sigma_w_rps[0] = prm.sigma_w_rps[1] = prm.sigma_w_rps[2] = 0.0f;
    prm.active_window = mode != 0 ? 1u : 0u;
    const float u[6] = {0, 0, 0, 0, 0, 0};
    const int64_t t_map = mode == 2 ? 250000 : 0;
    int a = 0;
    for (int seed = 1; seed <= 10; seed++) {
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, (uint64_t)seed), LSLAM_OK);
        assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
        assert_int_equal(lslam3_control(f, t_map, u), LSLAM_OK);
        lslam3_point_t lm[2] = {{{2.0f, 0.5f, 0.0f}, {1e-3f, 0, 0, 1e-3f, 0, 1e-3f}, 1u},
                                {{2.0f, -0.5f, 0.0f}, {1e-3f, 0, 0, 1e-3f, 0, 1e-3f}, 2u}};
        assert_int_equal(lslam3_observe_points(f, t_map, lm, 2), LSLAM_OK);
        if (mode != 0) {
            /* a scan of somewhere else: A and B, unseen for one, are frozen after it */
            lslam3_point_t far = {{-3.0f, 5.0f, 1.0f}, {1e-3f, 0, 0, 1e-3f, 0, 1e-3f}, 3u};
            assert_int_equal(lslam3_control(f, 500000, u), LSLAM_OK);
            assert_int_equal(lslam3_observe_points(f, 500000, &far, 1), LSLAM_OK);
            assert_int_equal(lslam3_active_count(f, 0), 1);
        }
        assert_int_equal(lslam3_control(f, 1000000, u), LSLAM_OK);
        float P[6];
        assert_int_equal(lslam3_particle(f, 0, NULL, P, NULL), LSLAM_OK);
        *sd_y = sqrt((double)P[3]);
        /* seen 0.4 m from A, 0.6 m from B; marker B's id */
        lslam3_point_t z = {{2.0f, 0.1f, 0.0f}, {1e-3f, 0, 0, 1e-3f, 0, 1e-3f}, 2u};
        assert_int_equal(lslam3_observe_points(f, 1000000, &z, 1), LSLAM_OK);
        assert_int_equal(lslam3_counters(f)->updates, 100);
        for (uint16_t i = 0; i < prm.n_particles; i++) {
            /* A and B are the particle's first two landmarks; the one seen in the last scan */
            const lslam3_landmark_t *l = f->particle[i].lm;
            assert_true(l[0].last_seen != l[1].last_seen);
            const int took_a = l[0].last_seen > l[1].last_seen;
            if (mode != 2) {
                /* from the known start: matched to A the robot moves to +0.4, to B to -0.6 */
                float p[3];
                assert_int_equal(lslam3_particle(f, i, p, NULL, NULL), LSLAM_OK);
                assert_true(fabsf(p[1] - k_p0[1] - (took_a ? 0.4f : -0.6f)) < 0.05f);
            }
            a += took_a;
        }
    }
    free(f);
    return a;
}

/* Sampled association: at the mean every particle takes the likelier landmark A; ranked at a
 * position drawn from its filter, a particle takes A exactly when its draw lies on A's side of
 * the midpoint, P(dp_y > -0.1) = Phi(0.1 / sd_y), within 4 binomial sd over 1000 particles,
 * with A and B in the dense filter and frozen from the known start; A and B frozen with their
 * correlation to the robot dropped are ranked at their marginal (A for all); known association
 * is unaffected (marker B for all) */
static void sampled_association_tries_both_landmarks(void **state)
{
    (void)state;
    for (int mode = 0; mode <= 2; mode++) {
        double sd;
        assert_int_equal(choosing_a(0, 0, mode, &sd), 1000);
        const int a = choosing_a(1, 0, mode, &sd);
        ASSERT_SAMPLED_SHARE(a, mode, sd);
        assert_int_equal(choosing_a(1, 1, mode, &sd), 0);
    }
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
        assert_int_equal(lslam3_observe(f, (int64_t)k * 100000, obs, some_obs(obs, 6, 0)), LSLAM_OK);
    }
    double ws = 0, m[3] = {0, 0, 0};
    for (uint16_t i = 0; i < prm.n_particles; i++) {
        const double w = exp((double)lslam3_log_weight(f, i));
        float q[3];
        lslam3_particle(f, i, q, NULL, NULL);
        ws += w;
        for (int c = 0; c < 3; c++) m[c] += w * q[c];
    }
    assert_int_equal(lslam3_estimate(f, p, R), LSLAM_OK);
    for (int c = 0; c < 3; c++) assert_float_equal(p[c], m[c] / ws, 1e-5);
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

/* log N(v; 0, S) in double for a full 3 x 3 S, up to the constant */
static double ll3_d(double S[3][3], const double v[3])
{
    double Si[3][3];
    inv3(S, Si);
    const double det = S[0][0] * (S[1][1] * S[2][2] - S[1][2] * S[2][1]) - S[0][1] * (S[1][0] * S[2][2] - S[1][2] * S[2][0]) +
                       S[0][2] * (S[1][0] * S[2][1] - S[1][1] * S[2][0]);
    double d2 = 0;
    for (int c = 0; c < 3; c++)
        for (int d = 0; d < 3; d++) d2 += v[c] * Si[c][d] * v[d];
    return -0.5 * d2 - 0.5 * log(det);
}

/* as test_filter's oracle, in 6-DoF: from the measurement model z = theta - p + J eta + v alone
 * (theta independent of p, frozen from the known start; (p, eta) jointly Gaussian, Cov(p, eta)
 * = Cpe, Var(eta) = Seta): given p = mean + dp, eta is N(Cpe^T Pi dp, Seta - Cpe^T Pi Cpe) and
 * candidate X's innovation is y + dp - J E[eta | p], its covariance Pl + J Var(eta | p) J^T + Q;
 * the share of M draws dp ~ N(0, Ppp) that rank A above B. cross 1: that; 0: eta taken as
 * independent of p; -1: the correlation with the wrong sign. All packed {xx, xy, xz, yy, yz, zz}
 * but Cpe (row-major, Cpe[3 c + q] = Cov(p_c, eta_q)) and J (row-major) */
static double share_a_given_draws3(const float Ppp[6], const float Cpe[9], const float Seta[6], const float J[9],
                                   const float Q[6], const float Pl[2][6], const double y[2][3], int cross)
{
    double Pp[3][3], Pi[3][3], Se[3][3], C[3][3], Jd[3][3];
    for (int c = 0; c < 3; c++)
        for (int d = 0; d < 3; d++) {
            const int q = c <= d ? (c == 0 ? d : c + d + 1) : (d == 0 ? c : c + d + 1);
            Pp[c][d] = Ppp[q];
            Se[c][d] = Seta[q];
            C[c][d] = Cpe[3 * c + d];
            Jd[c][d] = J[3 * c + d];
        }
    inv3(Pp, Pi);
    double G[3][3]; /* Cpe^T Pi: E[eta | p] = G dp */
    for (int q = 0; q < 3; q++)
        for (int d = 0; d < 3; d++) {
            G[q][d] = 0;
            for (int c = 0; c < 3; c++) G[q][d] += C[c][q] * Pi[c][d];
        }
    double V[3][3]; /* Var(eta | p) */
    for (int q = 0; q < 3; q++)
        for (int t = 0; t < 3; t++) {
            V[q][t] = Se[q][t];
            for (int d = 0; d < 3 && cross != 0; d++) V[q][t] -= G[q][d] * C[d][t];
        }
    double S[2][3][3];
    for (int x = 0; x < 2; x++)
        for (int c = 0; c < 3; c++)
            for (int d = 0; d < 3; d++) {
                const int q = c <= d ? (c == 0 ? d : c + d + 1) : (d == 0 ? c : c + d + 1);
                double v = (double)Pl[x][q] + Q[q];
                for (int a = 0; a < 3; a++)
                    for (int b = 0; b < 3; b++) v += Jd[c][a] * V[a][b] * Jd[d][b];
                S[x][c][d] = v;
            }
    double L[3][3] = {{0}};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j <= i; j++) {
            double v = Pp[i][j];
            for (int k = 0; k < j; k++) v -= L[i][k] * L[j][k];
            L[i][j] = i == j ? sqrt(v) : v / L[j][j];
        }
    lslam_rng_t r;
    lslam_rng_seed(&r, 78);
    enum { M = 100000 };
    int a = 0;
    for (int t = 0; t < M; t++) {
        const double g[3] = {lslam_rng_normal(&r), lslam_rng_normal(&r), lslam_rng_normal(&r)};
        double dp[3], eta[3], v[2][3];
        for (int c = 0; c < 3; c++) dp[c] = L[c][0] * g[0] + L[c][1] * g[1] + L[c][2] * g[2];
        for (int q = 0; q < 3; q++) eta[q] = (double)cross * (G[q][0] * dp[0] + G[q][1] * dp[1] + G[q][2] * dp[2]);
        for (int x = 0; x < 2; x++)
            for (int c = 0; c < 3; c++) v[x][c] = y[x][c] + dp[c] - (Jd[c][0] * eta[0] + Jd[c][1] * eta[1] + Jd[c][2] * eta[2]);
        a += ll3_d(S[0], v[0]) > ll3_d(S[1], v[1]);
    }
    return (double)a / M;
}

/* Sampled association with the rotation proposal: the observation's deviation term J eta is
 * correlated with the drawn position (Cov(J eta, p) = J Cpe^T) and the likelihood given the draw
 * conditions it too (filter3.c eta_given_robot). A and B from the known start, frozen; the body
 * driven 1 s at 3 m/s with a noisy yaw rate (its rotation deviation and the position it moves
 * correlated, along y); then a point seen between them, B the likelier at the mean: ahead (A (12,
 * 0.75, 0), B (12, -0.25, 0), the point (12, 0, 0) from the start) and to the side (A (3.6, 9, 0),
 * B (2.8, 9, 0), the point (3, 9, 0): J's yaw column across the correlation, where a transposed
 * J Cpe^T would differ). The share of 1000 particles (10 seeds, alike before the scan - checked)
 * taking A is the double oracle's - the particle's own Ppp, Cpe, Seta; z = R z_body, Q = R Q_body
 * R^T and J = [z]x R (R_true = R exp([eta]x)) computed here - within 4 binomial sd; the oracles
 * without the correlation and (ahead) with its sign flipped are out of that reach */
static void sampled_association_conditions_the_rotation_deviation(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.n_particles = 100;
    prm.sampled_association = 1;
    prm.rotation_proposal = 1;
    prm.resample_ess_frac = 0.0f;
    prm.sigma_v_mps[0] = prm.sigma_v_mps[1] = prm.sigma_v_mps[2] = 0.02f;
    prm.sigma_w_rps[0] = prm.sigma_w_rps[1] = 0.0f;
    prm.sigma_w_rps[2] = 0.15f;
    prm.active_window = 1u;
    const float u0[6] = {0, 0, 0, 0, 0, 0};
    const float u[6] = {3.0f, 0, 0, 0, 0, 0};
    const float pc[6] = {1e-4f, 0, 0, 1e-4f, 0, 1e-4f};
    for (int side = 0; side <= 1; side++) {
        /* from the start (body = world at the start) */
        const float A[3] = {side ? 3.6f : 12.0f, side ? 9.0f : 0.75f, 0.0f};
        const float B[3] = {side ? 2.8f : 12.0f, side ? 9.0f : -0.25f, 0.0f};
        const float Z[3] = {side ? 3.0f : 12.0f, side ? 9.0f : 0.0f, 0.0f};
        int a = 0;
        double want = 0.0, without = 0.0, flipped = 0.0;
        float Ppp1[6], Cpe1[9];
        for (int seed = 1; seed <= 10; seed++) {
            assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, (uint64_t)seed), LSLAM_OK);
            assert_int_equal(lslam3_control(f, 0, u0), LSLAM_OK);
            lslam3_point_t lm[2] = {{{A[0], A[1], A[2]}, {0}, 1u}, {{B[0], B[1], B[2]}, {0}, 2u}};
            memcpy(lm[0].Q, pc, sizeof(pc));
            memcpy(lm[1].Q, pc, sizeof(pc));
            assert_int_equal(lslam3_observe_points(f, 0, lm, 2), LSLAM_OK);
            lslam3_point_t far = {{-3.0f, -5.0f, 1.0f}, {0}, 3u}; /* A and B frozen after it */
            memcpy(far.Q, pc, sizeof(pc));
            assert_int_equal(lslam3_observe_points(f, 0, &far, 1), LSLAM_OK);
            assert_int_equal(f->particle[0].lm[0].slot, LSLAM_NONE);
            assert_int_equal(f->particle[0].lm[1].slot, LSLAM_NONE);
            for (int k = 0; k <= 10; k++) assert_int_equal(lslam3_control(f, 100000 * k, k < 10 ? u : u0), LSLAM_OK);
            const lslam3_particle_t *pt = &f->particle[0];
            float p[3], Ppp[6], R[9];
            assert_int_equal(lslam3_particle(f, 0, p, Ppp, R), LSLAM_OK);
            assert_true(fabsf(p[0] - k_p0[0] - 3.0f) < 1e-3f && fabsf(p[1] - k_p0[1]) < 1e-4f);
            for (uint16_t i = 1; i < prm.n_particles; i++) { /* the particles alike before the scan */
                float Pi_[6];
                assert_int_equal(lslam3_particle(f, i, NULL, Pi_, NULL), LSLAM_OK);
                assert_memory_equal(Pi_, Ppp, sizeof(Ppp));
                assert_memory_equal(f->particle[i].Cpe, pt->Cpe, sizeof(pt->Cpe));
            }
            if (seed == 1) {
                memcpy(Ppp1, Ppp, sizeof(Ppp1));
                memcpy(Cpe1, pt->Cpe, sizeof(Cpe1));
            } else {
                assert_memory_equal(Ppp, Ppp1, sizeof(Ppp));
                assert_memory_equal(pt->Cpe, Cpe1, sizeof(Cpe1));
            }
            /* the point in the mean body frame: R^T (w - p) */
            const float w[3] = {k_p0[0] + Z[0] - p[0], k_p0[1] + Z[1] - p[1], k_p0[2] + Z[2] - p[2]};
            lslam3_point_t z = {{0}, {0}, 4u};
            for (int c = 0; c < 3; c++) z.z[c] = R[c] * w[0] + R[3 + c] * w[1] + R[6 + c] * w[2];
            memcpy(z.Q, pc, sizeof(pc));
            if (seed == 1) {
                /* z = R z_body, Q = R Q_body R^T, J = [z]x R: the measurement model's */
                float zw[3], Qw[6], J[9], Pl[2][6];
                double y[2][3];
                for (int c = 0; c < 3; c++) zw[c] = R[3 * c] * z.z[0] + R[3 * c + 1] * z.z[1] + R[3 * c + 2] * z.z[2];
                for (int c = 0; c < 3; c++)
                    for (int d = c; d < 3; d++) {
                        double v = 0;
                        for (int e = 0; e < 3; e++)
                            for (int g = 0; g < 3; g++) {
                                const int q = e <= g ? (e == 0 ? g : e + g + 1) : (g == 0 ? e : e + g + 1);
                                v += R[3 * c + e] * pc[q] * R[3 * d + g];
                            }
                        Qw[c == 0 ? d : c + d + 1] = (float)v;
                    }
                const float K[9] = {0, -zw[2], zw[1], zw[2], 0, -zw[0], -zw[1], zw[0], 0};
                for (int c = 0; c < 3; c++)
                    for (int d = 0; d < 3; d++)
                        J[3 * c + d] = K[3 * c] * R[d] + K[3 * c + 1] * R[3 + d] + K[3 * c + 2] * R[6 + d];
                for (int x = 0; x < 2; x++) {
                    const lslam3_landmark_t *l = &pt->lm[x];
                    memcpy(Pl[x], l->P, sizeof(Pl[x]));
                    for (int q = 0; q < 6; q++) assert_true(l->Pdep[q] == 0.0f); /* independent */
                    for (int c = 0; c < 3; c++) y[x][c] = (double)zw[c] - ((double)l->m[c] - p[c]);
                }
                want = share_a_given_draws3(Ppp, pt->Cpe, pt->Seta, J, Qw, (const float (*)[6])Pl,
                                            (const double (*)[3])y, 1);
                without = share_a_given_draws3(Ppp, pt->Cpe, pt->Seta, J, Qw, (const float (*)[6])Pl,
                                               (const double (*)[3])y, 0);
                flipped = share_a_given_draws3(Ppp, pt->Cpe, pt->Seta, J, Qw, (const float (*)[6])Pl,
                                               (const double (*)[3])y, -1);
                print_message("  %s: position sd y %.3f m, yaw deviation sd %.4f rad, corr(p_y, eta_z) %.2f\n",
                              side ? "to the side" : "ahead", sqrt(Ppp[3]), sqrt(pt->Seta[5]),
                              pt->Cpe[5] / sqrt(pt->Seta[5] * Ppp[3]));
            }
            assert_int_equal(lslam3_observe_points(f, 1000000, &z, 1), LSLAM_OK);
            for (uint16_t i = 0; i < prm.n_particles; i++) {
                const lslam3_landmark_t *l = f->particle[i].lm;
                assert_true(l[0].last_seen != l[1].last_seen);
                a += l[0].last_seen > l[1].last_seen;
            }
        }
        ASSERT_ORACLE_SHARE(a, want, without, flipped, !side);
    }
    free(f);
}

/* ---- the pose Gaussian between scans, against a Monte Carlo of the motion itself ------------- */

static uint64_t g_mc = 88172645463325252ull;
static double mc_normal(void)
{
    double u[2];
    for (int i = 0; i < 2; i++) {
        g_mc ^= g_mc << 13;
        g_mc ^= g_mc >> 7;
        g_mc ^= g_mc << 17;
        u[i] = ((double)(g_mc >> 11) + 0.5) / 9007199254740992.0;
    }
    return sqrt(-2.0 * log(u[0])) * cos(6.283185307179586 * u[1]);
}

/* R <- R exp([a]x) (Rodrigues), row-major, double */
static void mc_turn(double R[9], const double a[3])
{
    const double th = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    double E[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    if (th > 0.0) {
        const double k[3] = {a[0] / th, a[1] / th, a[2] / th};
        const double K[9] = {0, -k[2], k[1], k[2], 0, -k[0], -k[1], k[0], 0};
        double K2[9];
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++) {
                K2[3 * i + j] = K[3 * i] * K[j] + K[3 * i + 1] * K[3 + j] + K[3 * i + 2] * K[6 + j];
            }
        }
        for (int i = 0; i < 9; i++) {
            E[i] += sin(th) * K[i] + (1.0 - cos(th)) * K2[i];
        }
    }
    double out[9];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            out[3 * i + j] = R[3 * i] * E[j] + R[3 * i + 1] * E[3 + j] + R[3 * i + 2] * E[6 + j];
        }
    }
    memcpy(R, out, sizeof(out));
}

/* the rotation vector of M (a rotation near I), log map */
static void mc_log(const double M[9], double a[3])
{
    const double c = fmax(-1.0, fmin(1.0, 0.5 * (M[0] + M[4] + M[8] - 1.0)));
    const double th = acos(c);
    const double s = th < 1e-9 ? 0.5 : 0.5 * th / sin(th);
    a[0] = s * (M[7] - M[5]);
    a[1] = s * (M[2] - M[6]);
    a[2] = s * (M[3] - M[1]);
}

/* The 6-DoF pose Gaussian between scans - FastSLAM 2.0's pose and L-SLAM's position with its
 * rotation proposal's deviation - after the controls of a rigid body translating in 3-D (a
 * lateral and a vertical velocity, turning about every axis, noise on the velocity and every
 * rate), against the sample covariance of 20 000 draws of the motion itself (each interval's
 * rates and velocity drawn, the rotation turned exactly in double, the translation at the
 * interval's midpoint rotation). Four drives: ten controls 0.1 s apart (the cross terms the
 * Jacobians carry over many intervals), three 0.2 s apart (those one interval's rate noise
 * makes: it turns the rotation and, through the midpoint, the translation), and one and two
 * controls with the rates' noise alone (the translation's covariance then all the midpoint
 * rotation's error turning the velocity, and the Jacobian's half turn carrying it on). Every entry of the
 * 6 x 6 [dp, dtheta] (R_true = R exp([dtheta]x)) within 0.04 of the draws' as a correlation (the
 * sampling error is about 0.01; without the in-interval cross term the three-control drive is off
 * by 0.09), the position-rotation correlations above 0.25 (so a cross term left out, transposed
 * or of the wrong sign cannot hide under the tolerance), the mean within 3 mm / 1 mrad. */
static void pose_gaussian_drive(int steps, double dt, const float u[6], const float sv[3], const float sw[3], double tol)
{
    /* the draws */
    enum { N = 20000 };
    double (*dev)[6] = malloc(sizeof(double[6]) * N);
    assert_non_null(dev);
    for (int s = 0; s < N; s++) {
        double R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        double p[3] = {k_p0[0], k_p0[1], k_p0[2]};
        for (int k = 0; k < steps; k++) {
            double v[3], w[3];
            for (int c = 0; c < 3; c++) {
                v[c] = u[c] + sv[c] * mc_normal();
                w[c] = u[3 + c] + sw[c] * mc_normal();
            }
            double Rm[9];
            memcpy(Rm, R, sizeof(Rm));
            const double half[3] = {0.5 * dt * w[0], 0.5 * dt * w[1], 0.5 * dt * w[2]};
            mc_turn(Rm, half);
            for (int c = 0; c < 3; c++) {
                p[c] += dt * (Rm[3 * c] * v[0] + Rm[3 * c + 1] * v[1] + Rm[3 * c + 2] * v[2]);
            }
            const double whole[3] = {dt * w[0], dt * w[1], dt * w[2]};
            mc_turn(R, whole);
        }
        for (int c = 0; c < 3; c++) {
            dev[s][c] = p[c];
        }
        /* the rotation kept as its rotation vector (against I; rebuilt against the filter's mean) */
        double a[3];
        mc_log(R, a);
        dev[s][3] = a[0];
        dev[s][4] = a[1];
        dev[s][5] = a[2];
    }
    const lslam_filter_kind_t kinds[2] = {LSLAM_FILTER_FASTSLAM2, LSLAM_FILTER_LSLAM_EXACT};
    for (int v = 0; v < 2; v++) {
        lslam3_filter_t *f = new_filter3();
        lslam3_params_t prm;
        lslam3_params_default(&prm);
        prm.kind = kinds[v];
        prm.motion = LSLAM3_MOTION_RIGID;
        prm.rotation_proposal = 1;
        prm.n_particles = 1;
        for (int c = 0; c < 3; c++) {
            prm.sigma_v_mps[c] = sv[c];
            prm.sigma_w_rps[c] = sw[c];
        }
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
        for (int k = 0; k <= steps; k++) {
            assert_int_equal(lslam3_control(f, (int64_t)((double)k * dt * 1e6 + 0.5), u), LSLAM_OK);
        }
        const lslam3_particle_t *pt = &f->particle[0];
        double S[6][6];
        for (int i = 0; i < 6; i++) {
            for (int j = 0; j < 6; j++) {
                if (v == 0) {
                    S[i][j] = pt->P[6 * i + j];
                } else if (i < 3 && j < 3) { /* the dense filter's position block (packed rows) */
                    const int a = i < j ? i : j, b = i < j ? j : i;
                    S[i][j] = pt->P[a * LSLAM3_DENSE_DIM - a * (a - 1) / 2 + (b - a)];
                } else if (i < 3) {
                    S[i][j] = pt->Cpe[3 * i + (j - 3)];
                } else if (j < 3) {
                    S[i][j] = pt->Cpe[3 * j + (i - 3)];
                } else {
                    const int a = (i < j ? i : j) - 3, b = (i < j ? j : i) - 3;
                    S[i][j] = pt->Seta[a == 0 ? b : a + b + 1];
                }
            }
        }
        /* the draws' deviations from the filter's mean: dp, and log(Rf^T R_draw) - the draws kept
         * their rotation as log(R) against I, so R_draw = exp(a) is rebuilt */
        double Rf[9];
        for (int i = 0; i < 9; i++) Rf[i] = pt->R[i];
        double C[6][6] = {{0}};
        double mean_dp[3] = {0, 0, 0}, mean_dth[3] = {0, 0, 0};
        for (int s = 0; s < N; s++) {
            double Rd[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
            mc_turn(Rd, &dev[s][3]);
            double M[9];
            for (int i = 0; i < 3; i++) {
                for (int j = 0; j < 3; j++) {
                    M[3 * i + j] = Rf[i] * Rd[j] + Rf[3 + i] * Rd[3 + j] + Rf[6 + i] * Rd[6 + j];
                }
            }
            double e[6];
            for (int c = 0; c < 3; c++) e[c] = dev[s][c] - pt->x[c];
            mc_log(M, &e[3]);
            for (int c = 0; c < 3; c++) {
                mean_dp[c] += e[c] / N;
                mean_dth[c] += e[3 + c] / N;
            }
            for (int i = 0; i < 6; i++) {
                for (int j = 0; j < 6; j++) C[i][j] += e[i] * e[j] / N;
            }
        }
        double worst = 0.0, cross = 0.0;
        for (int i = 0; i < 6; i++) {
            for (int j = 0; j < 6; j++) {
                const double sc = sqrt(C[i][i] * C[j][j]);
                worst = fmax(worst, fabs(C[i][j] - S[i][j]) / sc);
                if (i < 3 && j >= 3) cross = fmax(cross, fabs(C[i][j]) / sc);
            }
        }
        print_message("  %d controls %.1f s apart, %s: largest difference as a correlation %.4f (tolerance %.2f), "
                      "largest position-rotation correlation %.2f; mean offset %.4f m, %.5f rad\n", steps, dt,
                      lslam_filter_name(kinds[v]), worst, tol, cross,
                      sqrt(mean_dp[0] * mean_dp[0] + mean_dp[1] * mean_dp[1] + mean_dp[2] * mean_dp[2]),
                      sqrt(mean_dth[0] * mean_dth[0] + mean_dth[1] * mean_dth[1] + mean_dth[2] * mean_dth[2]));
        assert_true(cross > 0.25);
        assert_true(worst < tol);
        for (int c = 0; c < 3; c++) {
            assert_true(fabs(mean_dp[c]) < 0.003 && fabs(mean_dth[c]) < 0.001);
        }
        free(f);
    }
    free(dev);
}

static void pose_gaussian_matches_the_motion(void **state)
{
    (void)state;
    const float u[6] = {2.0f, 0.6f, -0.4f, 0.15f, -0.25f, 0.35f};
    const float sv[3] = {0.2f, 0.15f, 0.1f};
    const float sw[3] = {0.06f, 0.05f, 0.08f};
    pose_gaussian_drive(10, 0.1, u, sv, sw, 0.04);
    pose_gaussian_drive(3, 0.2, u, sv, sw, 0.04);
    /* the rates' noise alone (no velocity noise): the translation's covariance is all the
     * midpoint rotation's error turning the velocity, dt^2 Rm [v]x A [v]x^T Rm^T */
    const float none[3] = {0.0f, 0.0f, 0.0f};
    const float sw_big[3] = {0.3f, 0.25f, 0.35f};
    pose_gaussian_drive(1, 0.2, u, none, sw_big, 0.04);
    pose_gaussian_drive(2, 0.2, u, none, sw_big, 0.04); /* and the Jacobian's half turn carrying it */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(params_check_names_the_field),
        cmocka_unit_test(bad_inputs_change_nothing),
        cmocka_unit_test(a_scan_repairs_rounding_and_faults_non_finite),
        cmocka_unit_test(fastslam2_pose_gaussian_is_checked),
        cmocka_unit_test(pose_gaussian_matches_the_motion),
        cmocka_unit_test(matches_are_counted_as_in_the_planar_filter),
        cmocka_unit_test(fastslam2_weighs_each_match_once),
        cmocka_unit_test(a_landmark_started_without_a_slot_keeps_its_marginal),
        cmocka_unit_test(the_association_distance_is_the_joint_gaussians),
        cmocka_unit_test(an_aided_rotation_clears_the_pose_gaussians_rotation),
        cmocka_unit_test(fastslam_azimuth_innovation_is_wrapped),
        cmocka_unit_test(a_full_dense_filter_is_counted),
        cmocka_unit_test(a_full_landmark_table_is_counted),
        cmocka_unit_test(a_reentry_without_a_slot_weighs_as_ignored),
        cmocka_unit_test(bounded_with_room_is_exact),
        cmocka_unit_test(freezing_keeps_the_marginal),
        cmocka_unit_test(reentry_from_a_known_pose_does_not_inflate),
        cmocka_unit_test(reentry_is_conservative),
        cmocka_unit_test(known_ids_stay_the_datas),
        cmocka_unit_test(rotations_spread_as_the_rate_noise),
        cmocka_unit_test(resampling_copies_whole_particles),
        cmocka_unit_test(fastslam_draws_the_translation),
        cmocka_unit_test(fastslam_landmarks_are_the_linear_posterior),
        cmocka_unit_test(fastslam2_draws_from_the_posterior),
        cmocka_unit_test(rotation_proposal_draws_from_the_posterior),
        cmocka_unit_test(rotation_proposal_drawn_first_is_the_posterior),
        cmocka_unit_test(estimate_is_the_weighted_mean),
        cmocka_unit_test(max_updates_bounds_the_updates),
        cmocka_unit_test(sampled_association_tries_both_landmarks),
        cmocka_unit_test(sampled_association_conditions_the_rotation_deviation),
    };
    return cmocka_run_group_tests_name("filter3", tests, NULL, NULL);
}
