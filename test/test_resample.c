/* Resampling: systematic counts, the ESS threshold, and copies that share nothing. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "helpers.h"

static const lslam_pose_t k_start = {0.0f, 0.0f, 0.0f};

/* drive a little so every particle has its own map, in the dense filter and the frozen store,
 * with tentative landmarks (promote_hits 3) and a heading deviation accumulated since the last
 * scan */
static void build_maps(lslam_filter_t *f, lslam_filter_kind_t kind, uint16_t np, uint64_t seed)
{
    lslam_params_t p;
    bicycle_params(&p, kind, np);
    p.active_slots = 2;     /* so that some landmarks are frozen */
    p.active_window = 1;
    p.promote_hits = 3;
    p.resample_ess_frac = 0.0f; /* no resampling while building */
    assert_int_equal(lslam_init(f, &p, &k_start, seed), LSLAM_OK);
    double pose[3] = {0, 0, 0};
    for (int step = 0; step < 40; step++) {
        const int64_t t = (int64_t)step * 100000;
        assert_int_equal(lslam_control(f, t, 2.0f, 0.05f), LSLAM_OK);
        lslam_obs_t o[5];
        for (int j = 0; j < 4; j++) o[j] = obs_of(pose, 5.0 + 4.0 * j + step * 0.2, 6.0 - 3.0 * j, LSLAM_ID_UNKNOWN);
        o[4] = obs_of(pose, 3.0 + 0.2 * step, -9.0, LSLAM_ID_UNKNOWN); /* seen once, at the last step */
        assert_int_equal(lslam_observe(f, t, o, step == 39 ? 5 : 4, NULL), LSLAM_OK);
        pose[0] += 0.2;
    }
    assert_int_equal(lslam_control(f, 4000000, 2.0f, 0.05f), LSLAM_OK);
}

#define SAME(field, count) (memcmp(A->field, B->field, sizeof(A->field[0]) * (size_t)(count)) == 0)

/* every part of particle b that particle a uses equals a's (the copy's contract: pose, its
 * Gaussians, the landmark records, the grid, the tentative list, the slots, the dense filter,
 * lslam-paper's per-landmark filters and track, and the step's landmark history) */
static int particle_state_equal(const lslam_filter_t *f, uint16_t a, uint16_t b)
{
    const lslam_particle_t *A = &f->particle[a];
    const lslam_particle_t *B = &f->particle[b];
    if (A->n_lm != B->n_lm || A->n_active != B->n_active || A->n_tent != B->n_tent) return 0;
    const size_t n = 2u + 2u * A->n_active;
    if (!SAME(pose, 3) || !SAME(Ppose, 6) || !SAME(hp, 3) || !SAME(cum_u, 2) || !SAME(cum_q, 3)) return 0;
    if (!SAME(grid, LSLAM_GRID_BUCKETS) || !SAME(tent, A->n_tent) || !SAME(slot_lm, A->n_active)) return 0;
    if (!SAME(lm, A->n_lm) || !SAME(x, n) || !SAME(P, packed_index(f->dense_stride, n, n))) return 0;
    if (!SAME(plm, A->n_lm) || !SAME(track, LSLAM_SMOOTH_WINDOW) || A->track_head != B->track_head ||
        A->track_len != B->track_len)
        return 0;
    return memcmp(f->obs_lm[a], f->obs_lm[b], sizeof(f->obs_lm[0][0]) * f->n_last_obs) == 0;
}

static void copies_share_nothing(void **state)
{
    (void)state;
    lslam_filter_t *f = new_filter();
    assert_non_null(f);
    const lslam_filter_kind_t kinds[4] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_FASTSLAM1, LSLAM_FILTER_FASTSLAM2,
                                          LSLAM_FILTER_LSLAM_PAPER};
    for (int k = 0; k < 4; k++) {
        build_maps(f, kinds[k], 4, 5);
        const lslam_particle_t *p2 = &f->particle[2];
        assert_true(p2->n_lm >= 4);
        assert_true(p2->n_tent >= 1);
        if (kinds[k] == LSLAM_FILTER_LSLAM) {
            assert_true(p2->n_active == 2);
        }
        if (kinds[k] == LSLAM_FILTER_LSLAM_PAPER) {
            assert_true(p2->track_len > 1);
        }
        /* the particles differ before: each drew its own headings */
        assert_false(particle_state_equal(f, 2, 0));
        /* make particle 2 the only one with weight: every particle becomes a copy of it, at a scan
         * without observations (the heading deviation's Gaussian is kept over it) and at one with */
        double pose[3] = {8.0, 0.0, 0.0};
        const lslam_obs_t o[2] = {obs_of(pose, 12.0, 3.0, LSLAM_ID_UNKNOWN), obs_of(pose, 16.0, -3.0, LSLAM_ID_UNKNOWN)};
        for (int with_obs = 0; with_obs < 2; with_obs++) {
            for (uint16_t i = 0; i < 4; i++) f->pf.logw[i] = (i == 2) ? 0.0f : -500.0f;
            f->prm.resample_ess_frac = 0.75f;
            lslam_step_report_t rep;
            assert_int_equal(lslam_observe(f, 4000000, o, with_obs ? 2 : 0, &rep), LSLAM_OK);
            assert_int_equal(rep.resampled, 1);
            if (kinds[k] == LSLAM_FILTER_LSLAM && !with_obs) assert_true(p2->hp[0] > 0.0f);
            for (uint16_t i = 0; i < 4; i++) {
                assert_int_equal(f->pf.parent[i], 2);
                assert_true(particle_state_equal(f, 2, i));
            }
        }
        /* the copies go on independently: each draws its own heading (no resampling now) */
        f->prm.resample_ess_frac = 0.0f;
        assert_int_equal(lslam_control(f, 4100000, 2.0f, 0.0f), LSLAM_OK);
        assert_int_equal(lslam_observe(f, 4200000, o, 2, NULL), LSLAM_OK);
        assert_false(particle_state_equal(f, 0, 1) && particle_state_equal(f, 0, 2) && particle_state_equal(f, 0, 3));
        assert_int_equal(f->cnt.numeric_faults, 0);
    }
    free(f);
}

/* weights are taken relative to the best before exp: log weights far below zero (a long run of
 * unlikely scans) still give the right ESS, and the best particle's weight is 0 afterwards */
static void weights_are_relative_to_the_best(void **state)
{
    (void)state;
    lslam_filter_t *f = new_filter();
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_FASTSLAM1, 4);
    p.resample_ess_frac = 0.0f;
    assert_int_equal(lslam_init(f, &p, &k_start, 1), LSLAM_OK);
    for (uint16_t i = 0; i < 4; i++) f->pf.logw[i] = -200.0f - (float)i;
    lslam_step_report_t rep;
    assert_int_equal(lslam_observe(f, 0, NULL, 0, &rep), LSLAM_OK);
    double s1 = 0, s2 = 0;
    for (int i = 0; i < 4; i++) {
        s1 += exp(-i);
        s2 += exp(-2.0 * i);
        assert_float_equal(f->pf.logw[i], -(float)i, 1e-4);
    }
    assert_float_equal(rep.ess, s1 * s1 / s2, 1e-4);
    free(f);
}

static void systematic_counts_are_floor_or_ceil(void **state)
{
    (void)state;
    lslam_filter_t *f = new_filter();
    const float w[5] = {0.5f, 0.2f, 0.15f, 0.1f, 0.05f};
    double mean[5] = {0};
    for (uint64_t seed = 0; seed < 2000; seed++) {
        lslam_params_t p;
        bicycle_params(&p, LSLAM_FILTER_FASTSLAM1, 5);
        p.resample_ess_frac = 1.0f;
        assert_int_equal(lslam_init(f, &p, &k_start, seed), LSLAM_OK);
        for (uint16_t i = 0; i < 5; i++) {
            f->pf.logw[i] = logf(w[i]);
            f->particle[i].pose[0] = (float)i; /* a tag */
        }
        assert_int_equal(lslam_observe(f, 0, NULL, 0, NULL), LSLAM_OK);
        int count[5] = {0};
        for (uint16_t i = 0; i < 5; i++) count[(int)f->particle[i].pose[0]]++;
        for (int i = 0; i < 5; i++) {
            const float nw = 5.0f * w[i];
            assert_true(count[i] == (int)floorf(nw) || count[i] == (int)ceilf(nw));
            assert_true(f->pf.logw[i] == 0.0f);
            mean[i] += count[i] / 2000.0;
        }
    }
    /* unbiased: the mean count over the seeds is N w (a count is floor or ceil: its standard
     * deviation is at most 0.5, the mean's over 2000 seeds at most 0.011; 0.04 is 3.6 of those) */
    for (int i = 0; i < 5; i++) {
        print_message("  particle %d: weight %.2f, mean count %.3f\n", i, w[i], mean[i]);
        assert_true(fabs(mean[i] - 5.0 * w[i]) < 0.04);
    }
    free(f);
}

static void ess_threshold(void **state)
{
    (void)state;
    lslam_filter_t *f = new_filter();
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_FASTSLAM1, 4);
    p.resample_ess_frac = 0.75f;
    assert_int_equal(lslam_init(f, &p, &k_start, 1), LSLAM_OK);
    /* weights (1, 1, 1, 0.25): ESS = 3.25^2 / 3.0625 = 3.45 >= 3: no resampling */
    for (uint16_t i = 0; i < 4; i++) f->pf.logw[i] = i == 3 ? logf(0.25f) : 0.0f;
    lslam_step_report_t rep;
    assert_int_equal(lslam_observe(f, 0, NULL, 0, &rep), LSLAM_OK);
    assert_int_equal(rep.resampled, 0);
    assert_float_equal(rep.ess, 3.25f * 3.25f / 3.0625f, 1e-4);
    /* (1, 0.1, 0.1, 0.1): ESS = 1.69 / 1.03 = 1.64 < 3: resampling */
    for (uint16_t i = 0; i < 4; i++) f->pf.logw[i] = i == 0 ? 0.0f : logf(0.1f);
    assert_int_equal(lslam_observe(f, 0, NULL, 0, &rep), LSLAM_OK);
    assert_int_equal(rep.resampled, 1);
    assert_int_equal(f->cnt.resamples, 1);
    free(f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(copies_share_nothing),
        cmocka_unit_test(systematic_counts_are_floor_or_ceil),
        cmocka_unit_test(ess_threshold),
        cmocka_unit_test(weights_are_relative_to_the_best),
    };
    return cmocka_run_group_tests_name("resample", tests, NULL, NULL);
}
