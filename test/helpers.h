/* Shared helpers of the C tests: a filter on the heap, bicycle parameters, exact observations. */
#ifndef LSLAM_TEST_HELPERS_H
#define LSLAM_TEST_HELPERS_H

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lslam/lslam.h"

/* entry (i, j) of a dense filter's covariance: its packed upper triangle of capacity st
 * (src/densekf.h) */
static inline size_t packed_index(size_t st, size_t i, size_t j)
{
    if (i > j) {
        const size_t t = i;
        i = j;
        j = t;
    }
    return i * st - i * (i + 1u) / 2u + j;
}

static inline lslam_filter_t *new_filter(void)
{
    lslam_filter_t *f = (lslam_filter_t *)calloc(1, sizeof(lslam_filter_t));
    return f;
}

/* cmocka fixtures: a zeroed filter in *state, freed after */
static inline int filter_setup(void **state)
{
    *state = new_filter();
    return *state == NULL;
}

static inline int filter_teardown(void **state)
{
    free(*state);
    return 0;
}

static inline void bicycle_params(lslam_params_t *p, lslam_filter_kind_t k, uint16_t n)
{
    lslam_params_default(p, k);
    p->n_particles = n;
    p->vehicle = lslam_car_bicycle(4.0f);
    p->sigma_v_mps = 0.3f;
    p->sigma_steer_rad = 0.02f;
    p->sigma_range_m = 0.1f;
    p->sigma_bearing_rad = 0.0175f;
    p->max_range_m = 30.0f;
    p->fov_rad = 6.2831853f;
}

/* the dense slots and the landmark records name each other: slot u holds landmark slot_lm[u],
 * whose record says slot u; every landmark with a slot is one of the n_active */
static inline void check_slots(const lslam_particle_t *pt)
{
    uint16_t with_slot = 0;
    for (uint16_t l = 0; l < pt->n_lm; l++) {
        if (pt->lm[l].slot != LSLAM_NONE) {
            with_slot++;
            assert_true(pt->lm[l].slot < pt->n_active);
            assert_int_equal(pt->slot_lm[pt->lm[l].slot], l);
        }
    }
    assert_int_equal(with_slot, pt->n_active);
}

/* exact range-bearing observation of (x, y) from pose */
static inline lslam_obs_t obs_of(const double pose[3], double x, double y, uint32_t id)
{
    lslam_obs_t o;
    const double dx = x - pose[0], dy = y - pose[1];
    o.range_m = (float)sqrt(dx * dx + dy * dy);
    double b = atan2(dy, dx) - pose[2];
    while (b > M_PI) b -= 2 * M_PI;
    while (b <= -M_PI) b += 2 * M_PI;
    o.bearing_rad = (float)b;
    o.id = id;
    return o;
}

/* the truth of planar_ring_drive at step k: the pose, and landmark j of its ring */
static inline void planar_ring_truth(int k, double pose[3])
{
    const double t = 0.1 * k, w = 0.2, r = 10.0;
    pose[0] = r * sin(w * t);
    pose[1] = r - r * cos(w * t);
    pose[2] = w * t;
}

static inline void planar_ring_landmark(int j, double lm[2])
{
    const double a = 6.283185307 * j / 16.0;
    lm[0] = 14.0 * cos(a);
    lm[1] = 10.0 + 14.0 * sin(a);
}

/* a ring of 16 landmarks around a circle the car drives (ids 0 .. 15); the odometry and the ranges with a small
 * deterministic noise; a scan every other control; steps k0 .. k1 - 1 (each step's inputs depend
 * on k only) */
static inline void planar_ring_drive(lslam_filter_t *f, int k0, int k1, float est[][3])
{
    for (int k = k0; k < k1; k++) {
        const double w = 0.2, r = 10.0;
        double pose[3];
        planar_ring_truth(k, pose);
        const double nz = 0.05 * sin(12.9898 * k); /* deterministic noise */
        const float steer = (float)atan(4.0 * w / (r * w)) + (float)(0.01 * nz);
        assert_int_equal(lslam_control(f, (int64_t)k * 100000, (float)(r * w + nz), steer), LSLAM_OK);
        if (k % 2 != 0) continue;
        lslam_obs_t o[8];
        uint16_t n = 0;
        for (int j = 0; j < 16 && n < 8; j++) {
            double lm[2];
            planar_ring_landmark(j, lm);
            lslam_obs_t z = obs_of(pose, lm[0], lm[1], (uint32_t)j);
            if (z.range_m > 12.0f || fabsf(z.bearing_rad) > 1.4f) continue;
            z.range_m += (float)(0.05 * sin(78.233 * (k * 16 + j)));
            o[n++] = z;
        }
        assert_int_equal(lslam_observe(f, (int64_t)k * 100000, o, n, NULL), LSLAM_OK);
        if (est != NULL) {
            lslam_pose_t e;
            assert_int_equal(lslam_estimate(f, &e, NULL), LSLAM_OK);
            est[k][0] = e.x_m;
            est[k][1] = e.y_m;
            est[k][2] = e.phi_rad;
        }
    }
}

/* Sampled association's share (test_filter, test_filter3): of 1000 particles, a took the
 * nearer landmark A. mode 2 (landmarks frozen with their robot correlation dropped, ranked at the
 * marginal): all of them; else Phi(0.1 / sd), the drawn position's deviation on A's side of the
 * midpoint, within 4 binomial standard deviations. Needs cmocka.h included before. */
#define ASSERT_SAMPLED_SHARE(a, mode, sd)                                                           \
    do {                                                                                           \
        if ((mode) == 2) {                                                                         \
            assert_int_equal((a), 1000);                                                           \
        } else {                                                                                   \
            const double pa_ = 0.5 * erfc(-0.1 / (sd) / sqrt(2.0));                                \
            print_message("  sampled (%s): %d of 1000 take A, expected %.1f (sd %.3f m)\n",        \
                          (mode) == 1 ? "frozen" : "dense", (a), 1000.0 * pa_, (sd));               \
            assert_true(fabs((a) - 1000.0 * pa_) < 4.0 * sqrt(1000.0 * pa_ * (1.0 - pa_)));         \
        }                                                                                          \
    } while (0)

/* the share a (of 1000 particles) taking landmark A against the oracle's want, within 4
 * binomial sd; the test's power: the oracle without the deviation's correlation (without) and,
 * when sign_too, the one with its sign flipped (flipped) more than 1.5 times that away */
#define ASSERT_ORACLE_SHARE(a, want, without, flipped, sign_too)                                      \
    do {                                                                                           \
        const double sd_ = 4.0 * sqrt(1000.0 * (want) * (1.0 - (want)));                           \
        print_message("  %d of 1000 take A: expected %.1f (%.1f without the correlation, %.1f "    \
                      "with its sign flipped), tolerance %.1f\n",                                  \
                      (a), 1000.0 * (want), 1000.0 * (without), 1000.0 * (flipped), sd_);           \
        assert_true(fabs(1000.0 * ((want) - (without))) > 1.5 * sd_);                              \
        assert_true(!(sign_too) || fabs(1000.0 * ((want) - (flipped))) > 1.5 * sd_);               \
        assert_true(fabs((a)-1000.0 * (want)) < sd_);                                              \
    } while (0)

#endif
