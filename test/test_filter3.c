/* The 6-DoF filter's contract beyond the oracle (test_oracle3): refused inputs change nothing
 * and are counted, a full dense filter is counted and loses nothing already mapped, the sampled
 * rotations spread as the rate noise says, resampling copies whole particles, the estimate. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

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
    assert_true(same_but_counters(f, before));
    assert_int_equal(lslam3_counters(f)->rejected_inputs - rej0, 10);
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
    pts[1].z[2] = 0.3f;
    assert_int_equal(lslam3_observe_points(f, 1000000, pts, 2), LSLAM_ERR_TIME);
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, LSLAM3_MAX_OBS + 1), LSLAM_ERR_CAPACITY);
    assert_int_equal(lslam3_observe_points(f, 1200000, NULL, 1), LSLAM_ERR_ARG);
    assert_true(same_but_counters(f, before));
    assert_int_equal(lslam3_counters(f)->rejected_inputs - rej1, 8);
    /* and the valid points go in */
    assert_int_equal(lslam3_observe_points(f, 1200000, pts, 2), LSLAM_OK);
    free(f);
    free(before);
}

/* more landmarks than the dense filter holds: the rest are counted, the mapped ones kept */
static void a_full_dense_filter_is_counted(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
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
            assert_int_equal(lslam3_control(f, (int64_t)k * 100000, u), LSLAM_OK);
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
            const uint16_t n = (uint16_t)(3u + 3u * a->n_lm);
            assert_int_equal(a->n_lm, b->n_lm);
            assert_memory_equal(a->x, b->x, n * sizeof(float));
            for (uint16_t r = 0; r < n; r++) {
                assert_memory_equal(&a->P[r * LSLAM3_DENSE_DIM], &b->P[r * LSLAM3_DENSE_DIM], n * sizeof(float));
            }
            assert_memory_equal(a->lm_id, b->lm_id, a->n_lm * sizeof(uint32_t));
            assert_memory_equal(a->last_seen, b->last_seen, a->n_lm * sizeof(uint32_t));
        }
    }
    print_message("  %d pairs of copies after %u resamplings\n", pairs, lslam3_counters(f)->resamples);
    assert_true(pairs > 2);
    free(f);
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(bad_inputs_change_nothing),
        cmocka_unit_test(a_full_dense_filter_is_counted),
        cmocka_unit_test(known_ids_stay_the_datas),
        cmocka_unit_test(rotations_spread_as_the_rate_noise),
        cmocka_unit_test(resampling_copies_whole_particles),
        cmocka_unit_test(estimate_is_the_weighted_mean),
    };
    return cmocka_run_group_tests_name("filter3", tests, NULL, NULL);
}
