/* The core built with tiny capacities (test.mk: 4 particles, 6 landmarks, 2 active slots,
 * 4 observations, 2 tentative, 8 grid buckets): every full pool is reported, never overflowed. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "helpers.h"
#include "internal.h"

_Static_assert(LSLAM_MAX_LANDMARKS == 6 && LSLAM_MAX_ACTIVE == 2 && LSLAM_MAX_OBS == 4, "tiny build");

static const lslam_pose_t k_start = {0.0f, 0.0f, 0.0f};

/* the filter with a guard zone after it: nothing may be written past the struct */
#define GUARD 4096
static lslam_filter_t *guarded_filter(void)
{
    unsigned char *m = calloc(1, sizeof(lslam_filter_t) + GUARD);
    memset(m + sizeof(lslam_filter_t), 0xA5, GUARD);
    return (lslam_filter_t *)m;
}
static void check_guard(const lslam_filter_t *f)
{
    const unsigned char *g = (const unsigned char *)f + sizeof(lslam_filter_t);
    for (size_t i = 0; i < GUARD; i++) assert_int_equal(g[i], 0xA5);
}

static void scan_of(lslam_filter_t *f, int64_t t, const double pose[3], const double (*lm)[2], int n,
                    lslam_status_t expect)
{
    lslam_obs_t o[8];
    for (int j = 0; j < n; j++) o[j] = obs_of(pose, lm[j][0], lm[j][1], LSLAM_ID_UNKNOWN);
    assert_int_equal(lslam_observe(f, t, o, (uint16_t)n, NULL), expect);
}

static void landmark_pool_full_is_counted(void **state)
{
    (void)state;
    lslam_filter_t *f = guarded_filter();
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_FASTSLAM1, 2);
    assert_int_equal(lslam_init(f, &p, &k_start, 1), LSLAM_OK);
    const double pose[3] = {0, 0, 0};
    const double a[4][2] = {{5, 5}, {10, 5}, {15, 5}, {20, 5}};
    const double b[4][2] = {{5, -5}, {10, -5}, {15, -5}, {20, -5}};
    scan_of(f, 0, pose, a, 4, LSLAM_OK);
    scan_of(f, 0, pose, b, 4, LSLAM_OK); /* 8 landmarks for a pool of 6 */
    for (int i = 0; i < 2; i++) assert_int_equal(f->particle[i].n_lm, 6);
    assert_int_equal(f->cnt.pool_full, 4); /* 2 per particle */
    /* a full pool keeps working: the known landmarks are still matched */
    scan_of(f, 0, pose, a, 4, LSLAM_OK);
    assert_int_equal(f->cnt.matched, 8);
    const double five[5][2] = {{1, 1}, {2, 2}, {3, 3}, {4, 4}, {5, 6}};
    scan_of(f, 0, pose, five, 5, LSLAM_ERR_CAPACITY);
    check_guard(f);
    free(f);
}

static void dense_slots_full_evicts_least_recent(void **state)
{
    (void)state;
    lslam_filter_t *f = guarded_filter();
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM_EXACT, 1); /* capacity: 2 slots */
    assert_int_equal(lslam_init(f, &p, &k_start, 1), LSLAM_OK);
    const double pose[3] = {0, 0, 0};
    const double a[2][2] = {{5, 5}, {10, 5}};
    const double b[1][2] = {{15, -5}};
    scan_of(f, 0, pose, a, 2, LSLAM_OK);
    assert_int_equal(f->particle[0].n_active, 2);
    scan_of(f, 100000, pose, b, 1, LSLAM_OK); /* third landmark: the oldest is frozen */
    assert_int_equal(f->particle[0].n_active, 2);
    assert_int_equal(f->cnt.dense_full, 1);
    assert_int_equal(f->cnt.frozen, 1);
    /* re-observing the frozen one brings it back by covariance intersection */
    scan_of(f, 200000, pose, a, 1, LSLAM_OK);
    assert_int_equal(f->cnt.reentered, 1);
    /* three landmarks in one scan with two slots: the third is started frozen, not lost */
    const double c[3][2] = {{7, -7}, {9, 9}, {12, 0}};
    scan_of(f, 300000, pose, c, 3, LSLAM_OK);
    assert_int_equal(f->particle[0].n_lm, 6);
    assert_int_equal(f->particle[0].n_active, 2);
    assert_int_equal(f->cnt.numeric_faults, 0);
    check_guard(f);
    free(f);
}

static void tentative_landmarks_are_deleted_when_unseen(void **state)
{
    (void)state;
    lslam_filter_t *f = new_filter();
    const lslam_filter_kind_t kinds[3] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_FASTSLAM1, LSLAM_FILTER_LSLAM_PAPER};
    for (int k = 0; k < 3; k++) {
        lslam_params_t p;
        bicycle_params(&p, kinds[k], 1);
        p.promote_hits = 3;
        p.delete_misses = 2;
        p.fov_rad = 3.14159f;
        assert_int_equal(lslam_init(f, &p, &k_start, 1), LSLAM_OK);
        const double pose[3] = {0, 0, 0};
        const double real[1][2] = {{10, 2}};
        const double ghost[2][2] = {{8, -3}, {10, 2}}; /* the first is a one-off false detection */
        scan_of(f, 0, pose, ghost, 2, LSLAM_OK);
        assert_int_equal(f->particle[0].n_tent, 2);
        check_slots(&f->particle[0]);
        const double third[3][2] = {{10, 2}, {8, -3}, {20, 5}};
        scan_of(f, 100000, pose, third, 3, LSLAM_OK); /* tentative list full: the third is refused */
        assert_int_equal(f->cnt.pool_full, 1);
        scan_of(f, 200000, pose, real, 1, LSLAM_OK); /* ghost missed once (in view) */
        check_slots(&f->particle[0]);
        scan_of(f, 300000, pose, real, 1, LSLAM_OK); /* missed twice: deleted (the real one moves into
                                                         its record); real promoted */
        check_slots(&f->particle[0]);
        assert_int_equal(f->cnt.deleted, 1);
        assert_int_equal(f->cnt.promoted, 1);
        assert_int_equal(f->particle[0].n_lm, 1);
        assert_int_equal(f->particle[0].n_tent, 0);
        assert_int_equal(f->particle[0].lm[0].confirmed, 1);
        /* the remaining landmark is still found through the grid after the swap-remove */
        const uint32_t m0 = f->cnt.matched;
        scan_of(f, 400000, pose, real, 1, LSLAM_OK);
        assert_int_equal(f->cnt.matched, m0 + 1);
        assert_int_equal(f->cnt.numeric_faults, 0);
    }
    free(f);
}

static void a_full_tentative_list_evicts_the_oldest(void **state)
{
    (void)state;
    /* tentative landmarks never seen again and never deleted (delete_misses = 0) must not stop the
     * mapping: the one seen longest ago is evicted, and a new landmark gets in at the next scan */
    lslam_filter_t *f = guarded_filter();
    const lslam_filter_kind_t kinds[2] = {LSLAM_FILTER_FASTSLAM1, LSLAM_FILTER_LSLAM};
    for (int k = 0; k < 2; k++) {
        lslam_params_t p;
        bicycle_params(&p, kinds[k], 1);
        p.promote_hits = 3;
        p.delete_misses = 0;
        assert_int_equal(lslam_init(f, &p, &k_start, 1), LSLAM_OK);
        const double pose[3] = {0, 0, 0};
        const double ab[2][2] = {{5, 5}, {10, -5}};
        const double c[1][2] = {{20, 3}};
        scan_of(f, 0, pose, ab, 2, LSLAM_OK);
        assert_int_equal(f->particle[0].n_tent, 2); /* both seen in this scan: kept */
        assert_int_equal(f->cnt.evicted, 0);
        scan_of(f, 100000, pose, c, 1, LSLAM_OK); /* the list is full: c refused, the oldest evicted */
        assert_int_equal(f->cnt.pool_full, 1);
        assert_int_equal(f->cnt.evicted, 1);
        assert_int_equal(f->particle[0].n_tent, 1);
        scan_of(f, 200000, pose, c, 1, LSLAM_OK); /* now c gets in */
        assert_int_equal(f->cnt.new_landmarks, 3);
        /* with 2 entries the list keeps 1 free: the last of a, b goes too, c (seen now) stays */
        assert_int_equal(f->cnt.evicted, 2);
        assert_int_equal(f->particle[0].n_lm, 1);
        lslam_landmark_est_t le;
        assert_int_equal(lslam_landmark_get(f, 0, 0, &le), LSLAM_OK);
        assert_true(fabsf(le.m[0] - 20.0f) < 0.5f && fabsf(le.m[1] - 3.0f) < 0.5f);
        assert_int_equal(f->cnt.numeric_faults, 0);
    }
    check_guard(f);
    free(f);
}

/* every landmark of the particle is in exactly one grid bucket chain, and nothing else is */
static void assert_grid_consistent(const lslam_particle_t *pt)
{
    uint16_t seen[LSLAM_MAX_LANDMARKS] = {0};
    for (uint32_t b = 0; b < LSLAM_GRID_BUCKETS; b++) {
        uint32_t steps = 0;
        for (uint16_t l = pt->grid[b]; l != LSLAM_NONE; l = pt->lm[l].next) {
            assert_true(l < pt->n_lm);
            assert_true(++steps <= pt->n_lm);
            seen[l]++;
        }
    }
    for (uint16_t l = 0; l < pt->n_lm; l++) assert_int_equal(seen[l], 1);
}

static void paper_track_follows_a_swap_remove(void **state)
{
    (void)state;
    /* lslam-paper keeps the landmarks of past scans for its smoothing pass. A tentative landmark
     * deleted by negative evidence is swap-removed: the last landmark takes its index, also when
     * that landmark was observed in the same scan. The renaming must reach the entry of this scan
     * (the bug: the entry was written after the deletion with the old index, and the next
     * smoothing pass moved a removed record in the grid, which later looped forever). */
    lslam_filter_t *f = guarded_filter();
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM_PAPER, 1);
    p.promote_hits = 3;
    p.delete_misses = 1;
    p.fov_rad = 3.14159f;
    assert_int_equal(lslam_init(f, &p, &k_start, 1), LSLAM_OK);
    const double pose[3] = {0, 0, 0};
    const double ab[2][2] = {{8, -3}, {10, 2}}; /* index 0: a (a one-off), index 1: b */
    const double b[1][2] = {{10, 2}};
    scan_of(f, 0, pose, ab, 2, LSLAM_OK);
    assert_grid_consistent(&f->particle[0]);
    scan_of(f, 100000, pose, b, 1, LSLAM_OK); /* a missed in view: deleted, b moves to index 0 */
    assert_int_equal(f->cnt.deleted, 1);
    assert_int_equal(f->particle[0].n_lm, 1);
    assert_grid_consistent(&f->particle[0]);
    for (int k = 2; k < 6; k++) { /* b again: the smoothing pass walks the entries back */
        scan_of(f, 100000 * k, pose, b, 1, LSLAM_OK);
        assert_grid_consistent(&f->particle[0]);
        for (uint16_t e = 0; e < LSLAM_SMOOTH_WINDOW; e++) {
            for (uint16_t j = 0; j < f->particle[0].track[e].n_obs; j++) {
                const uint16_t l = f->particle[0].track[e].lm[j];
                assert_true(l == LSLAM_NONE || l < f->particle[0].n_lm);
            }
        }
    }
    assert_int_equal(f->cnt.matched, 5);
    check_guard(f);
    free(f);
}

static void a_landmark_out_of_view_is_not_penalised(void **state)
{
    (void)state;
    lslam_filter_t *f = new_filter();
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_FASTSLAM1, 1);
    p.promote_hits = 3;
    p.delete_misses = 1;
    p.fov_rad = 3.14159f;
    assert_int_equal(lslam_init(f, &p, &k_start, 1), LSLAM_OK);
    const double pose[3] = {0, 0, 0};
    const double behind_later[1][2] = {{3, 8}};
    scan_of(f, 0, pose, behind_later, 1, LSLAM_OK);
    const double pose2[3] = {0, 0, M_PI}; /* turned round: (3, 8) is now behind */
    const lslam_obs_t none[1] = {{1.0f, 0.0f, LSLAM_ID_UNKNOWN}};
    (void)pose2;
    f->particle[0].pose[2] = 3.14159f;
    assert_int_equal(lslam_observe(f, 100000, none, 0, NULL), LSLAM_OK);
    assert_int_equal(f->cnt.deleted, 0);
    f->particle[0].pose[2] = 0.0f;
    assert_int_equal(lslam_observe(f, 200000, none, 0, NULL), LSLAM_OK);
    assert_int_equal(f->cnt.deleted, 1);
    free(f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(landmark_pool_full_is_counted),
        cmocka_unit_test(dense_slots_full_evicts_least_recent),
        cmocka_unit_test(tentative_landmarks_are_deleted_when_unseen),
        cmocka_unit_test(a_full_tentative_list_evicts_the_oldest),
        cmocka_unit_test(paper_track_follows_a_swap_remove),
        cmocka_unit_test(a_landmark_out_of_view_is_not_penalised),
    };
    return cmocka_run_group_tests_name("tiny", tests, NULL, NULL);
}
