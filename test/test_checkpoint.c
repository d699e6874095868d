/* A checkpoint of the whole filter (src/checkpoint.c): a run stopped at step k, its checkpoint
 * restored into another filter (one that had run elsewhere, with another seed) goes on bit for bit
 * as the uninterrupted run - every planar and 6-DoF kind, known and unknown association, tentative
 * landmarks - and ends in the same state (the same checkpoint bytes); a checkpoint cut, changed in
 * a bit, of another dimension, of another build or with a state the filter cannot run is refused
 * with its cause and the filter is left as it was. */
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

/* ---- the runner's checkpoint: the onboard path (filter + runner) stopped with samples held ---- */

enum { PUSHES = 2 * STEPS, HOLD_AT = 93 };

typedef struct {
    int64_t t;
    uint8_t kind;
    lslam_status_t st;
    float est[3];
} fed_t;

/* samples m0 .. m - 1 fed the same (time, kind, status, estimate) by both runs; the scans among them */
static int same_feeds(const fed_t *fa, const fed_t *fb, int m0, int m)
{
    int scans = 0;
    for (int i = m0; i < m; i++) {
        scans += fa[i].kind == LSLAM_SAMPLE_SCAN;
        assert_int_equal(fa[i].t, fb[i].t);
        assert_int_equal(fa[i].kind, fb[i].kind);
        assert_int_equal(fa[i].st, fb[i].st);
        assert_memory_equal(fa[i].est, fb[i].est, sizeof(fa[i].est));
    }
    return scans;
}

/* push i of the ring drive's samples in their arrival order: the odometry of step k, and the scan
 * of an even step one odometry late (out of order, inside the window) */
static void ring_push(lslam_runner_t *r, int i)
{
    const int k = i / 2;
    if (i % 2 == 0) {
        const double nz = 0.05 * sin(12.9898 * k);
        const float steer = (float)atan(4.0 * 0.2 / (10.0 * 0.2)) + (float)(0.01 * nz);
        assert_int_equal(lslam_runner_push_odometry(r, (int64_t)k * 100000, (float)(2.0 + nz), steer), LSLAM_OK);
        return;
    }
    const int ks = k - 1; /* the scan of the step before, pushed after this step's odometry */
    if (ks < 0 || ks % 2 != 0) return;
    double pose[3];
    planar_ring_truth(ks, pose);
    lslam_obs_t o[8];
    uint16_t n = 0;
    for (int j = 0; j < 16 && n < 8; j++) {
        double lm[2];
        planar_ring_landmark(j, lm);
        lslam_obs_t z = obs_of(pose, lm[0], lm[1], LSLAM_ID_UNKNOWN);
        if (z.range_m > 12.0f || fabsf(z.bearing_rad) > 1.4f) continue;
        z.range_m += (float)(0.05 * sin(78.233 * (ks * 16 + j)));
        o[n++] = z;
    }
    assert_int_equal(lslam_runner_push_scan(r, (int64_t)ks * 100000, o, n), LSLAM_OK);
}

/* what is due fed, each event and the estimate after it recorded at *m */
static void ring_feed(lslam_runner_t *r, fed_t *out, int *m, int drain)
{
    lslam_runner_event_t ev;
    while ((drain ? lslam_runner_drain(r, &ev) : lslam_runner_next(r, &ev)) == 1) {
        lslam_pose_t e;
        assert_int_equal(lslam_estimate(r->f, &e, NULL), LSLAM_OK);
        out[*m] = (fed_t){ev.t_us, ev.kind, ev.status, {e.x_m, e.y_m, e.phi_rad}};
        (*m)++;
    }
}

/* the filter's and the runner's checkpoints written while the runner holds samples, restored into
 * another filter and runner (that ran elsewhere): the same samples fed in the same order with the
 * same estimates to the bit, the same counters, the same bytes at the end; a runner checkpoint
 * refused (a filter's, cut, a flipped bit, queues it cannot go on with, a filter not initialised)
 * leaves the runner as it was */
static void a_resumed_runner_is_the_uninterrupted_one(void **state)
{
    (void)state;
    lslam_filter_t *a = new_filter(), *b = new_filter();
    lslam_runner_t *ra = calloc(1, sizeof(*ra)), *rb = calloc(1, sizeof(*rb)), *snap = calloc(1, sizeof(*snap));
    static fed_t fa[PUSHES], fb[PUSHES];
    lslam_params_t p;
    planar_params(&p, LSLAM_FILTER_LSLAM, 1);
    assert_int_equal(lslam_init(a, &p, &k_start, 3), LSLAM_OK);
    assert_int_equal(lslam_runner_init(ra, a, 150000), LSLAM_OK);
    int ma = 0, mb = 0, m0 = 0, held = 0;
    size_t lf = 0, lr = 0;
    static uint8_t rbuf[sizeof(lslam_runner_t) + 64];
    for (int i = 0; i < PUSHES; i++) {
        ring_push(ra, i);
        ring_feed(ra, fa, &ma, 0);
        if (i == HOLD_AT) {
            held = ra->q.n_odom + ra->q.n_scan;
            assert_int_equal(lslam_checkpoint_write(a, g_buf, CAP, &lf), LSLAM_OK);
            assert_int_equal(lslam_runner_checkpoint_write(ra, rbuf, sizeof(rbuf) - 1u - 63u, &lr), LSLAM_ERR_CAPACITY);
            assert_int_equal(lslam_runner_checkpoint_write(ra, rbuf, sizeof(rbuf), &lr), LSLAM_OK);
            assert_int_equal(lr, lslam_runner_checkpoint_bytes());
            mb = m0 = ma;
        }
    }
    ring_feed(ra, fa, &ma, 1);
    assert_true(held >= 2); /* the checkpoint was taken with samples held */
    /* b and rb: another seed and window, another stretch of the drive, then the checkpoints */
    lslam_params_t pb;
    planar_params(&pb, LSLAM_FILTER_FASTSLAM2, 0);
    assert_int_equal(lslam_init(b, &pb, &k_start, 99), LSLAM_OK);
    assert_int_equal(lslam_runner_init(rb, b, 120000), LSLAM_OK);
    for (int i = 0; i < 20; i++) {
        ring_push(rb, i);
        int scratch = 0;
        static fed_t junk[PUSHES];
        ring_feed(rb, junk, &scratch, 0);
    }
    lslam_ckpt_error_t why = LSLAM_CKPT_CRC;
    memcpy(snap, rb, sizeof(*rb));
    assert_int_equal(lslam_runner_checkpoint_restore(rb, b, g_buf, lf, &why), LSLAM_ERR_NUMERIC); /* a filter's */
    assert_int_equal(why, LSLAM_CKPT_KIND);
    assert_int_equal(lslam_checkpoint_restore(b, rbuf, lr, &why), LSLAM_ERR_NUMERIC); /* a runner's, for a filter */
    assert_int_equal(why, LSLAM_CKPT_KIND);
    assert_int_equal(lslam_runner_checkpoint_restore(rb, b, rbuf, lr - 1u, &why), LSLAM_ERR_NUMERIC);
    assert_int_equal(why, LSLAM_CKPT_TRUNCATED);
    rbuf[LSLAM_CKPT_HEADER_BYTES + 40] ^= 0x10u;
    assert_int_equal(lslam_runner_checkpoint_restore(rb, b, rbuf, lr, &why), LSLAM_ERR_NUMERIC);
    assert_int_equal(why, LSLAM_CKPT_CRC);
    rbuf[LSLAM_CKPT_HEADER_BYTES + 40] ^= 0x10u;
    static uint8_t bad[sizeof(rbuf)];
    memcpy(bad, rbuf, lr); /* a held slot's index beyond the queue, the CRC made right */
    lslam_runq_t q;
    memcpy(&q, bad + LSLAM_CKPT_HEADER_BYTES, sizeof(q));
    q.odom_order[0] = 250u;
    memcpy(bad + LSLAM_CKPT_HEADER_BYTES, &q, sizeof(q));
    memset(bad + 28, 0, 4);
    put_u32(bad + 28, lslam_crc_update(0xFFFFFFFFu, bad, lr) ^ 0xFFFFFFFFu);
    assert_int_equal(lslam_runner_checkpoint_restore(rb, b, bad, lr, &why), LSLAM_ERR_NUMERIC);
    assert_int_equal(why, LSLAM_CKPT_STATE);
    memcpy(bad, rbuf, lr); /* a slot both held and free (its index twice), the CRC made right */
    memcpy(&q, bad + LSLAM_CKPT_HEADER_BYTES, sizeof(q));
    assert_true(q.n_odom >= 1u && q.n_odom < LSLAM_RUNNER_ODOM);
    q.odom_free[0] = q.odom_order[0];
    memcpy(bad + LSLAM_CKPT_HEADER_BYTES, &q, sizeof(q));
    memset(bad + 28, 0, 4);
    put_u32(bad + 28, lslam_crc_update(0xFFFFFFFFu, bad, lr) ^ 0xFFFFFFFFu);
    assert_int_equal(lslam_runner_checkpoint_restore(rb, b, bad, lr, &why), LSLAM_ERR_NUMERIC);
    assert_int_equal(why, LSLAM_CKPT_STATE);
    memcpy(bad, rbuf, lr); /* the same for a scan slot */
    memcpy(&q, bad + LSLAM_CKPT_HEADER_BYTES, sizeof(q));
    q.scan_free[LSLAM_RUNNER_SCANS - 1 - q.n_scan] = q.scan_free[0];
    memcpy(bad + LSLAM_CKPT_HEADER_BYTES, &q, sizeof(q));
    memset(bad + 28, 0, 4);
    put_u32(bad + 28, lslam_crc_update(0xFFFFFFFFu, bad, lr) ^ 0xFFFFFFFFu);
    assert_int_equal(lslam_runner_checkpoint_restore(rb, b, bad, lr, &why), LSLAM_ERR_NUMERIC);
    assert_int_equal(why, LSLAM_CKPT_STATE);
    lslam_filter_t *cold = new_filter();
    memset(cold, 0, sizeof(*cold));
    assert_int_equal(lslam_runner_checkpoint_restore(rb, cold, rbuf, lr, &why), LSLAM_ERR_NUMERIC);
    assert_int_equal(why, LSLAM_CKPT_STATE); /* the filter not initialised */
    assert_memory_equal(rb, snap, sizeof(*rb)); /* every refusal left it as it was */
    /* restored: the rest of the drive */
    assert_int_equal(lslam_checkpoint_restore(b, g_buf, lf, NULL), LSLAM_OK);
    assert_int_equal(lslam_runner_checkpoint_restore(rb, b, rbuf, lr, &why), LSLAM_OK);
    assert_int_equal(why, LSLAM_CKPT_OK);
    assert_ptr_equal(rb->f, b);
    for (int i = HOLD_AT + 1; i < PUSHES; i++) {
        ring_push(rb, i);
        ring_feed(rb, fb, &mb, 0);
    }
    ring_feed(rb, fb, &mb, 1);
    assert_int_equal(mb, ma);
    assert_true(same_feeds(fa, fb, m0, ma) > 20); /* every sample fed after the stop */
    assert_memory_equal(&ra->q.cnt, &rb->q.cnt, sizeof(ra->q.cnt));
    size_t l1 = 0, l2 = 0;
    static uint8_t r2[sizeof(rbuf)];
    assert_int_equal(lslam_runner_checkpoint_write(ra, rbuf, sizeof(rbuf), &l1), LSLAM_OK);
    assert_int_equal(lslam_runner_checkpoint_write(rb, r2, sizeof(r2), &l2), LSLAM_OK);
    memset(rbuf + LSLAM_CKPT_HEADER_BYTES + offsetof(lslam_runner_t, f), 0, sizeof(void *)); /* zeroed already */
    assert_memory_equal(rbuf, r2, l1);
    print_message("  a runner checkpoint of %zu bytes taken with %d samples held; %d samples fed after it, the same\n",
                  lr, held, ma - m0);
    free(cold);
    free(a);
    free(b);
    free(ra);
    free(rb);
    free(snap);
}

/* push i of a straight 6-DoF flight (airplane, 1 m/s along x, from k_p0): a control every 0.1 s,
 * a scan of the landmarks within 6 m every other step, each pushed after the next control */
static void flight_push(lslam3_runner_t *r, int i)
{
    const int k = i / 2;
    if (i % 2 == 0) {
        const float u[6] = {1.0f + 0.02f * sinf(3.1f * (float)k), 0.01f * sinf(1.7f * (float)k), 0.0f, 0, 0, 0};
        assert_int_equal(lslam3_runner_push_control(r, (int64_t)k * 100000, u), LSLAM_OK);
        return;
    }
    const int ks = k - 1;
    if (ks < 0 || ks % 2 != 0) return;
    const double px = k_p0[0] + 0.1 * ks, py = k_p0[1], pz = k_p0[2];
    lslam3_obs_t o[16];
    uint16_t n = 0;
    for (int j = 0; j < 30 && n < 16; j++) {
        const double lx = 1.5 * j, ly = j % 2 ? 3.0 : -3.0, lz = 0.5 * (j % 3);
        const double dx = lx - px, dy = ly - py, dz = lz - pz, d = sqrt(dx * dx + dy * dy + dz * dz);
        if (d > 6.0 || dx < 0.5) continue;
        o[n].range_m = (float)(d + 0.01 * sin(7.7 * (ks * 30 + j)));
        o[n].az_rad = (float)atan2(dy, dx);
        o[n].el_rad = (float)atan2(dz, hypot(dx, dy));
        o[n].id = LSLAM_ID_UNKNOWN;
        n++;
    }
    assert_int_equal(lslam3_runner_push_scan(r, (int64_t)ks * 100000, o, n), LSLAM_OK);
}

static void flight_feed(lslam3_runner_t *r, fed_t *out, int *m, int drain)
{
    lslam_runner_event_t ev;
    while ((drain ? lslam3_runner_drain(r, &ev) : lslam3_runner_next(r, &ev)) == 1) {
        float p[3];
        assert_int_equal(lslam3_estimate(r->f, p, NULL), LSLAM_OK);
        out[*m] = (fed_t){ev.t_us, ev.kind, ev.status, {p[0], p[1], p[2]}};
        (*m)++;
    }
}

/* the same for the 6-DoF runner: stopped with samples held, restored onto another filter, it goes
 * on to the same events and estimates and ends in the same bytes; a planar runner's refused */
static void a_resumed_6dof_runner_is_the_uninterrupted_one(void **state)
{
    (void)state;
    lslam3_filter_t *a = new_filter3(), *b = new_filter3();
    lslam3_runner_t *ra = calloc(1, sizeof(*ra)), *rb = calloc(1, sizeof(*rb));
    static fed_t fa[PUSHES], fb[PUSHES];
    static uint8_t rbuf[sizeof(lslam3_runner_t) + 64], r2[sizeof(rbuf)];
    lslam3_params_t prm;
    ring_params(&prm, LSLAM_FILTER_LSLAM);
    prm.n_particles = 5;
    prm.known_association = 0;
    assert_int_equal(lslam3_init(a, &prm, k_p0, k_R0, 3), LSLAM_OK);
    assert_int_equal(lslam3_runner_init(ra, a, 150000), LSLAM_OK);
    int ma = 0, mb = 0, m0 = 0, held = 0;
    size_t lf = 0, lr = 0;
    for (int i = 0; i < PUSHES; i++) {
        flight_push(ra, i);
        flight_feed(ra, fa, &ma, 0);
        if (i == HOLD_AT) {
            held = ra->q.n_odom + ra->q.n_scan;
            assert_int_equal(lslam3_checkpoint_write(a, g_buf, CAP, &lf), LSLAM_OK);
            assert_int_equal(lslam3_runner_checkpoint_write(ra, rbuf, sizeof(rbuf), &lr), LSLAM_OK);
            assert_int_equal(lr, lslam3_runner_checkpoint_bytes());
            mb = m0 = ma;
        }
    }
    flight_feed(ra, fa, &ma, 1);
    assert_true(held >= 2);
    lslam3_params_t pb;
    ring_params(&pb, LSLAM_FILTER_FASTSLAM1);
    assert_int_equal(lslam3_init(b, &pb, k_p0, k_R0, 99), LSLAM_OK);
    assert_int_equal(lslam3_runner_init(rb, b, 120000), LSLAM_OK);
    for (int i = 0; i < 20; i++) {
        flight_push(rb, i);
        int scratch = 0;
        static fed_t junk[PUSHES];
        flight_feed(rb, junk, &scratch, 0);
    }
    lslam_ckpt_error_t why = LSLAM_CKPT_OK;
    lslam_runner_t *planar = calloc(1, sizeof(*planar));
    lslam_filter_t *pf = new_filter();
    lslam_params_t pp;
    planar_params(&pp, LSLAM_FILTER_LSLAM, 1);
    assert_int_equal(lslam_init(pf, &pp, &k_start, 1), LSLAM_OK);
    assert_int_equal(lslam_runner_init(planar, pf, 0), LSLAM_OK);
    size_t lp = 0;
    static uint8_t pbuf[sizeof(lslam_runner_t) + 64];
    assert_int_equal(lslam_runner_checkpoint_write(planar, pbuf, sizeof(pbuf), &lp), LSLAM_OK);
    assert_int_equal(lslam3_runner_checkpoint_restore(rb, b, pbuf, lp, &why), LSLAM_ERR_NUMERIC);
    assert_true(why == LSLAM_CKPT_KIND || why == LSLAM_CKPT_BUILD); /* another dimension's */
    assert_int_equal(lslam3_checkpoint_restore(b, g_buf, lf, NULL), LSLAM_OK);
    assert_int_equal(lslam3_runner_checkpoint_restore(rb, b, rbuf, lr, &why), LSLAM_OK);
    assert_ptr_equal(rb->f, b);
    for (int i = HOLD_AT + 1; i < PUSHES; i++) {
        flight_push(rb, i);
        flight_feed(rb, fb, &mb, 0);
    }
    flight_feed(rb, fb, &mb, 1);
    assert_int_equal(mb, ma);
    assert_true(same_feeds(fa, fb, m0, ma) > 20);
    size_t l1 = 0, l2 = 0;
    assert_int_equal(lslam3_runner_checkpoint_write(ra, rbuf, sizeof(rbuf), &l1), LSLAM_OK);
    assert_int_equal(lslam3_runner_checkpoint_write(rb, r2, sizeof(r2), &l2), LSLAM_OK);
    assert_memory_equal(rbuf, r2, l1);
    assert_true(lslam3_landmark_count(a, 0) > 5u);
    free(planar);
    free(pf);
    free(a);
    free(b);
    free(ra);
    free(rb);
}

int main(void)
{
    g_buf = malloc(CAP + 1u);
    g_buf2 = malloc(CAP + 1u);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_resumed_planar_run_is_the_uninterrupted_run),
        cmocka_unit_test(a_resumed_6dof_run_is_the_uninterrupted_run),
        cmocka_unit_test(bad_checkpoints_are_refused_with_their_cause),
        cmocka_unit_test(a_resumed_runner_is_the_uninterrupted_one),
        cmocka_unit_test(a_resumed_6dof_runner_is_the_uninterrupted_one),
    };
    const int rc = cmocka_run_group_tests(tests, NULL, NULL);
    free(g_buf);
    free(g_buf2);
    return rc;
}
