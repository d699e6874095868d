/* A checkpoint of the whole filter (src/checkpoint.c): a run stopped at step k, its checkpoint
 * restored into another filter (one that had run elsewhere, with another seed) goes on bit for bit
 * as the uninterrupted run - every planar and 6-DoF kind, known and unknown association, tentative
 * landmarks - and ends in the same state (the same checkpoint bytes); a checkpoint cut, changed in
 * a bit, of another dimension, of another build or with a state the filter cannot run is refused
 * with its cause and the filter is left as it was. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "helpers.h"
#include "helpers3.h"
#include "bytes.h"
#include "lslam/checkpoint.h"
#include "lslam/mapio.h"

enum { STEPS = 120, STOP = 47 };

static const lslam_pose_t k_start = {0.0f, 0.0f, 0.0f};

static uint8_t *g_buf, *g_buf2;
#define CAP (LSLAM_CKPT_HEADER_BYTES + sizeof(lslam_filter_t) + sizeof(lslam3_filter_t))

static void planar_params(lslam_params_t *p, lslam_filter_kind_t k, int mode)
{
    bicycle_params(p, k, 6);
    p->fov_rad = 3.1415927f;
    p->max_range_m = 12.0f;
    p->known_association = (uint8_t)(mode == 0);
    if (mode == 2) {
        p->promote_hits = 3;
        p->delete_misses = 4;
        p->active_slots = 4;
    }
}

static void a_resumed_planar_run_is_the_uninterrupted_run(void **state)
{
    (void)state;
    lslam_filter_t *a = new_filter(), *b = new_filter();
    static float ea[STEPS][3], eb[STEPS][3];
    for (int k = 0; k < LSLAM_FILTER_COUNT; k++) {
        for (int mode = 0; mode < 3; mode++) { /* known; unknown; unknown with tentatives, 4 slots */
            lslam_params_t p;
            planar_params(&p, (lslam_filter_kind_t)k, mode);
            assert_int_equal(lslam_init(a, &p, &k_start, 3), LSLAM_OK);
            planar_ring_drive(a, 0, STOP, ea);
            size_t len = 0;
            assert_int_equal(lslam_checkpoint_write(a, g_buf, CAP, &len), LSLAM_OK);
            assert_int_equal(len, lslam_checkpoint_bytes(a));
            planar_ring_drive(a, STOP, STEPS, ea);
            /* b: another kind, another seed, another stretch of the drive, then the checkpoint */
            memset(b, 0xa5, sizeof(*b));
            lslam_params_t pb;
            planar_params(&pb, (lslam_filter_kind_t)((k + 1) % LSLAM_FILTER_COUNT), (mode + 1) % 3);
            assert_int_equal(lslam_init(b, &pb, &k_start, 99), LSLAM_OK);
            planar_ring_drive(b, 0, STOP / 2, NULL);
            lslam_ckpt_error_t why = LSLAM_CKPT_CRC;
            assert_int_equal(lslam_checkpoint_restore(b, g_buf, len, &why), LSLAM_OK);
            assert_int_equal(why, LSLAM_CKPT_OK);
            planar_ring_drive(b, STOP, STEPS, eb);
            for (int s = STOP; s < STEPS; s += 2) assert_memory_equal(ea[s], eb[s], sizeof(ea[s]));
            assert_memory_equal(&a->cnt, &b->cnt, sizeof(a->cnt));
            size_t la = 0, lb = 0;
            assert_int_equal(lslam_checkpoint_write(a, g_buf, CAP, &la), LSLAM_OK);
            assert_int_equal(lslam_checkpoint_write(b, g_buf2, CAP, &lb), LSLAM_OK);
            assert_int_equal(la, lb);
            assert_memory_equal(g_buf, g_buf2, la); /* the same state to the byte */
            if (k == 0 && mode == 2)
                print_message("  %s, tentatives: %zu bytes for %u particles (%u landmarks in the first)\n",
                              lslam_filter_name((lslam_filter_kind_t)k), la, p.n_particles, lslam_landmark_count(a, 0));
        }
    }
    free(a);
    free(b);
}

static void ring_estimates(lslam3_filter_t *f, int k, void *ctx)
{
    float (*est)[12] = ctx;
    assert_int_equal(lslam3_estimate(f, est[k], &est[k][3]), LSLAM_OK);
}

static void a_resumed_6dof_run_is_the_uninterrupted_run(void **state)
{
    (void)state;
    lslam3_filter_t *a = new_filter3(), *b = new_filter3();
    static float ea[STEPS][12], eb[STEPS][12];
    const lslam_filter_kind_t kinds[4] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_EXACT, LSLAM_FILTER_FASTSLAM1,
                                          LSLAM_FILTER_FASTSLAM2};
    for (int v = 0; v < 4; v++) {
        for (int known = 0; known <= 1; known++) {
            lslam3_params_t prm;
            ring_params(&prm, kinds[v]);
            prm.n_particles = 5;
            prm.known_association = (uint8_t)known;
            prm.active_slots = 6;
            assert_int_equal(lslam3_init(a, &prm, k_p0, k_R0, 3), LSLAM_OK);
            ring_drive_from(a, 0, STOP, 0, ring_estimates, ea);
            size_t len = 0;
            assert_int_equal(lslam3_checkpoint_write(a, g_buf, CAP, &len), LSLAM_OK);
            assert_int_equal(len, lslam3_checkpoint_bytes(a));
            ring_drive_from(a, STOP, STEPS, 0, ring_estimates, ea);
            memset(b, 0xa5, sizeof(*b));
            lslam3_params_t pb;
            ring_params(&pb, kinds[(v + 1) % 4]);
            assert_int_equal(lslam3_init(b, &pb, k_p0, k_R0, 99), LSLAM_OK);
            ring_drive_from(b, 0, STOP / 2, 0, NULL, NULL);
            assert_int_equal(lslam3_checkpoint_restore(b, g_buf, len, NULL), LSLAM_OK);
            ring_drive_from(b, STOP, STEPS, 0, ring_estimates, eb);
            for (int s = STOP; s < STEPS; s++) assert_memory_equal(ea[s], eb[s], sizeof(ea[s]));
            size_t la = 0, lb = 0;
            assert_int_equal(lslam3_checkpoint_write(a, g_buf, CAP, &la), LSLAM_OK);
            assert_int_equal(lslam3_checkpoint_write(b, g_buf2, CAP, &lb), LSLAM_OK);
            assert_int_equal(la, lb);
            assert_memory_equal(g_buf, g_buf2, la);
            assert_true(lslam3_landmark_count(a, 0) > 3u);
        }
    }
    free(a);
    free(b);
}

/* the CRC again after the header was patched */
static void reseal(uint8_t *buf, size_t len)
{
    memset(buf + 28, 0, 4);
    const uint32_t c = lslam_crc32(buf, len);
    put_u32(buf + 28, c);
}

static void expect_refused(lslam_filter_t *f, const lslam_filter_t *snap, const uint8_t *buf, size_t len,
                           lslam_ckpt_error_t want, lslam_status_t st_want)
{
    lslam_ckpt_error_t why = LSLAM_CKPT_OK;
    assert_int_equal(lslam_checkpoint_restore(f, buf, len, &why), st_want);
    assert_int_equal(why, want);
    assert_memory_equal(f, snap, sizeof(*f)); /* untouched */
}

static void bad_checkpoints_are_refused_with_their_cause(void **state)
{
    (void)state;
    lslam_filter_t *a = new_filter(), *f = new_filter(), *snap = new_filter();
    lslam_params_t p;
    planar_params(&p, LSLAM_FILTER_LSLAM, 2);
    p.n_particles = 2;
    assert_int_equal(lslam_init(a, &p, &k_start, 3), LSLAM_OK);
    planar_ring_drive(a, 0, 30, NULL);
    size_t len = 0;
    assert_int_equal(lslam_checkpoint_write(a, g_buf, CAP, &len), LSLAM_OK);
    /* a buffer too small: refused, nothing written */
    memset(g_buf2, 0x5a, 64);
    assert_int_equal(lslam_checkpoint_write(a, g_buf2, len - 1u, NULL), LSLAM_ERR_CAPACITY);
    for (int i = 0; i < 64; i++) assert_int_equal(g_buf2[i], 0x5a);
    lslam_filter_t *u = new_filter();
    assert_int_equal(lslam_checkpoint_write(u, g_buf2, CAP, NULL), LSLAM_ERR_ARG); /* not initialised */
    assert_int_equal(lslam_checkpoint_bytes(u), 0);
    free(u);
    assert_int_equal(lslam_init(f, &p, &k_start, 7), LSLAM_OK);
    planar_ring_drive(f, 0, 9, NULL);
    memcpy(snap, f, sizeof(*f));
    /* every bit of the header and 3000 of the payload flipped, one at a time */
    uint64_t s = 1;
    for (int i = 0; i < 8 * (int)LSLAM_CKPT_HEADER_BYTES + 3000; i++) {
        const size_t bit = i < 8 * (int)LSLAM_CKPT_HEADER_BYTES ? (size_t)i
                                                                 : 8u * LSLAM_CKPT_HEADER_BYTES + (size_t)(d_unif(&s) * 8.0 * (double)(len - LSLAM_CKPT_HEADER_BYTES));
        memcpy(g_buf2, g_buf, len);
        g_buf2[bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
        lslam_ckpt_error_t why = LSLAM_CKPT_OK;
        assert_int_not_equal(lslam_checkpoint_restore(f, g_buf2, len, &why), LSLAM_OK);
        assert_int_not_equal(why, LSLAM_CKPT_OK);
        if (bit >= 8u * LSLAM_CKPT_HEADER_BYTES) assert_int_equal(why, LSLAM_CKPT_CRC);
    }
    assert_memory_equal(f, snap, sizeof(*f));
    /* cut anywhere, a byte more */
    const size_t cuts[5] = {0, 3, LSLAM_CKPT_HEADER_BYTES - 1u, LSLAM_CKPT_HEADER_BYTES + 10u, len - 1u};
    for (int i = 0; i < 5; i++) {
        expect_refused(f, snap, g_buf, cuts[i], cuts[i] < 4u && cuts[i] > 0u ? LSLAM_CKPT_TRUNCATED
                                                  : cuts[i] == 0u ? LSLAM_CKPT_TRUNCATED : LSLAM_CKPT_TRUNCATED,
                       LSLAM_ERR_NUMERIC);
    }
    memcpy(g_buf2, g_buf, len);
    g_buf2[len] = 0;
    expect_refused(f, snap, g_buf2, len + 1u, LSLAM_CKPT_SIZE, LSLAM_ERR_NUMERIC);
    /* not a checkpoint; another format; another build; another state size */
    memcpy(g_buf2, g_buf, len);
    g_buf2[0] = 'X';
    expect_refused(f, snap, g_buf2, len, LSLAM_CKPT_MAGIC, LSLAM_ERR_NUMERIC);
    memcpy(g_buf2, g_buf, len);
    put_u16(g_buf2 + 4, 2);
    reseal(g_buf2, len);
    expect_refused(f, snap, g_buf2, len, LSLAM_CKPT_VERSION, LSLAM_ERR_NUMERIC);
    memcpy(g_buf2, g_buf, len);
    put_u32(g_buf2 + 8, (uint32_t)LSLAM_BUILD_KEY ^ 1u);
    reseal(g_buf2, len);
    expect_refused(f, snap, g_buf2, len, LSLAM_CKPT_BUILD, LSLAM_ERR_BUILD);
    memcpy(g_buf2, g_buf, len);
    put_u32(g_buf2 + 20, (uint32_t)sizeof(lslam_particle_t) + 4u);
    reseal(g_buf2, len);
    expect_refused(f, snap, g_buf2, len, LSLAM_CKPT_BUILD, LSLAM_ERR_BUILD);
    /* a state the filter cannot run, sealed: its parameters refused; not initialised */
    memcpy(g_buf2, g_buf, len);
    float bad = -1.0f;
    memcpy(g_buf2 + LSLAM_CKPT_HEADER_BYTES + offsetof(lslam_filter_t, prm) + offsetof(lslam_params_t, sigma_range_m),
           &bad, sizeof(bad));
    reseal(g_buf2, len);
    expect_refused(f, snap, g_buf2, len, LSLAM_CKPT_STATE, LSLAM_ERR_NUMERIC);
    memcpy(g_buf2, g_buf, len);
    g_buf2[LSLAM_CKPT_HEADER_BYTES + offsetof(lslam_filter_t, initialised)] = 0;
    reseal(g_buf2, len);
    expect_refused(f, snap, g_buf2, len, LSLAM_CKPT_STATE, LSLAM_ERR_NUMERIC);
    /* the planar checkpoint to a 6-DoF filter, and back */
    lslam3_filter_t *f3 = new_filter3();
    lslam_ckpt_error_t why = LSLAM_CKPT_OK;
    assert_int_equal(lslam3_checkpoint_restore(f3, g_buf, len, &why), LSLAM_ERR_NUMERIC);
    assert_int_equal(why, LSLAM_CKPT_KIND);
    lslam3_params_t p3;
    ring_params(&p3, LSLAM_FILTER_LSLAM);
    assert_int_equal(lslam3_init(f3, &p3, k_p0, k_R0, 1), LSLAM_OK);
    size_t len3 = 0;
    assert_int_equal(lslam3_checkpoint_write(f3, g_buf2, CAP, &len3), LSLAM_OK);
    expect_refused(f, snap, g_buf2, len3, LSLAM_CKPT_KIND, LSLAM_ERR_NUMERIC);
    assert_int_equal(lslam_checkpoint_restore(NULL, g_buf, len, NULL), LSLAM_ERR_ARG);
    assert_int_equal(lslam_checkpoint_restore(f, NULL, len, NULL), LSLAM_ERR_ARG);
    assert_string_equal(lslam_ckpt_error_str(LSLAM_CKPT_BUILD), "written by a build of other capacities or layout");
    free(f3);
    free(a);
    free(f);
    free(snap);
}

int main(void)
{
    g_buf = malloc(CAP + 1u);
    g_buf2 = malloc(CAP + 1u);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_resumed_planar_run_is_the_uninterrupted_run),
        cmocka_unit_test(a_resumed_6dof_run_is_the_uninterrupted_run),
        cmocka_unit_test(bad_checkpoints_are_refused_with_their_cause),
    };
    const int rc = cmocka_run_group_tests(tests, NULL, NULL);
    free(g_buf);
    free(g_buf2);
    return rc;
}
