/* Resampling: systematic counts, the ESS threshold, and copies that share nothing. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "helpers.h"

static const lslam_pose_t k_start = {0.0f, 0.0f, 0.0f};

/* drive a little so every particle has its own map, in the dense filter and the frozen store */
static void build_maps(lslam_filter_t *f, lslam_filter_kind_t kind, uint16_t np, uint64_t seed)
{
    lslam_params_t p;
    bicycle_params(&p, kind, np);
    p.active_slots = 2;     /* so that some landmarks are frozen */
    p.active_window = 1;
    p.resample_ess_frac = 0.0f; /* no resampling while building */
    assert_int_equal(lslam_init(f, &p, &k_start, seed), LSLAM_OK);
    double pose[3] = {0, 0, 0};
    for (int step = 0; step < 40; step++) {
        const int64_t t = (int64_t)step * 100000;
        lslam_control(f, t, 2.0f, 0.05f);
        lslam_obs_t o[4];
        for (int j = 0; j < 4; j++) o[j] = obs_of(pose, 5.0 + 4.0 * j + step * 0.2, 6.0 - 3.0 * j, LSLAM_ID_UNKNOWN);
        assert_int_equal(lslam_observe(f, t, o, 4, NULL), LSLAM_OK);
        pose[0] += 0.2;
    }
}

static int particle_maps_equal(const lslam_filter_t *f, uint16_t a, uint16_t b)
{
    const lslam_particle_t *A = &f->particle[a];
    const lslam_particle_t *B = &f->particle[b];
    if (A->n_lm != B->n_lm || A->n_active != B->n_active || memcmp(A->pose, B->pose, sizeof(A->pose)) != 0)
        return 0;
    if (memcmp(A->lm, B->lm, A->n_lm * sizeof(A->lm[0])) != 0) return 0;
    const size_t n = 2u + 2u * A->n_active;
    if (memcmp(A->x, B->x, n * sizeof(float)) != 0) return 0;
    if (memcmp(A->P, B->P, n * f->dense_stride * sizeof(float)) != 0) return 0;
    return memcmp(A->grid, B->grid, sizeof(A->grid)) == 0;
}

static void copies_share_nothing(void **state)
{
    (void)state;
    lslam_filter_t *f = new_filter();
    assert_non_null(f);
    const lslam_filter_kind_t kinds[3] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_FASTSLAM1, LSLAM_FILTER_LSLAM_PAPER};
    for (int k = 0; k < 3; k++) {
        build_maps(f, kinds[k], 4, 5);
        assert_true(f->particle[0].n_lm >= 4);
        /* make particle 2 the only one with weight: every particle becomes a copy of it */
        for (uint16_t i = 0; i < 4; i++) f->pf.logw[i] = (i == 2) ? 0.0f : -50.0f;
        f->prm.resample_ess_frac = 0.75f;
        lslam_step_report_t rep;
        assert_int_equal(lslam_observe(f, 4000000, NULL, 0, &rep), LSLAM_OK);
        assert_int_equal(rep.resampled, 1);
        for (uint16_t i = 0; i < 4; i++) assert_true(particle_maps_equal(f, 2, i));
        /* change the map of one copy: no other particle may see it (a shared buffer would) */
        lslam_particle_t *p1 = &f->particle[1];
        const float before = f->particle[3].lm[0].m[0];
        p1->lm[0].m[0] += 100.0f;
        p1->x[2] += 100.0f;
        p1->P[0] += 100.0f;
        for (uint16_t i = 0; i < 4; i++) {
            if (i == 1) continue;
            assert_true(f->particle[i].lm[0].m[0] == before);
            assert_true(particle_maps_equal(f, 2, i));
        }
        assert_false(particle_maps_equal(f, 2, 1));
        /* the copies keep working independently */
        double pose[3] = {8.0, 0.0, 0.0};
        lslam_obs_t o = obs_of(pose, 12.0, 3.0, LSLAM_ID_UNKNOWN);
        assert_int_equal(lslam_control(f, 4100000, 2.0f, 0.0f), LSLAM_OK);
        assert_int_equal(lslam_observe(f, 4200000, &o, 1, NULL), LSLAM_OK);
        assert_int_equal(f->cnt.numeric_faults, 0);
    }
    free(f);
}

static void systematic_counts_are_floor_or_ceil(void **state)
{
    (void)state;
    lslam_filter_t *f = new_filter();
    const float w[5] = {0.5f, 0.2f, 0.15f, 0.1f, 0.05f};
    for (uint64_t seed = 0; seed < 200; seed++) {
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
        }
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
    lslam_observe(f, 0, NULL, 0, &rep);
    assert_int_equal(rep.resampled, 0);
    assert_float_equal(rep.ess, 3.25f * 3.25f / 3.0625f, 1e-4);
    /* (1, 0.1, 0.1, 0.1): ESS = 1.69 / 1.03 = 1.64 < 3: resampling */
    for (uint16_t i = 0; i < 4; i++) f->pf.logw[i] = i == 0 ? 0.0f : logf(0.1f);
    lslam_observe(f, 0, NULL, 0, &rep);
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
    };
    return cmocka_run_group_tests_name("resample", tests, NULL, NULL);
}
