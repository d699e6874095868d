/* The runner: samples pushed in any order within the window reach the filter in time order
 * (ties in push order); late, duplicate, full and bad pushes are refused and counted; the
 * window and the clock decide when a sample is due; a shuffled drive gives exactly the
 * estimates of the direct loop. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "helpers.h"
#include "lslam/runner.h"
#include "sim.h"

static const lslam_pose_t k_start = {0.0f, 0.0f, 0.0f};

typedef struct {
    lslam_filter_t *f;
    lslam_runner_t *r;
} fixture_t;

static int setup(void **state)
{
    fixture_t *x = calloc(1, sizeof(*x));
    x->f = new_filter();
    x->r = calloc(1, sizeof(*x->r));
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 4);
    if (lslam_init(x->f, &p, &k_start, 1) != LSLAM_OK) return 1;
    *state = x;
    return 0;
}

static int teardown(void **state)
{
    fixture_t *x = *state;
    free(x->f);
    free(x->r);
    free(x);
    return 0;
}

/* feed every due sample; record the kinds and times */
static int run_due(lslam_runner_t *r, int64_t *t, uint8_t *kind, int cap)
{
    int n = 0;
    lslam_runner_event_t ev;
    while (lslam_runner_next(r, &ev) == 1) {
        assert_int_equal(ev.status, LSLAM_OK);
        if (n < cap) {
            t[n] = ev.t_us;
            kind[n] = ev.kind;
        }
        n++;
    }
    return n;
}

static void init_checks_its_arguments(void **state)
{
    fixture_t *x = *state;
    assert_int_equal(lslam_runner_init(NULL, x->f, 0), LSLAM_ERR_ARG);
    assert_int_equal(lslam_runner_init(x->r, NULL, 0), LSLAM_ERR_ARG);
    assert_int_equal(lslam_runner_init(x->r, x->f, -1), LSLAM_ERR_ARG);
    /* a caller of other capacities (test_build has the whole case): the key, and the size, each */
    assert_int_equal(lslam_runner_init_build(x->r, x->f, 0, LSLAM_BUILD_KEY ^ 1u, sizeof(*x->r)), LSLAM_ERR_BUILD);
    assert_int_equal(lslam_runner_init_build(x->r, x->f, 0, LSLAM_BUILD_KEY, sizeof(*x->r) - 8u), LSLAM_ERR_BUILD);
    lslam_filter_t *g = new_filter(); /* never initialised */
    assert_int_equal(lslam_runner_init(x->r, g, 0), LSLAM_ERR_STATE);
    free(g);
    assert_int_equal(lslam_runner_init(x->r, x->f, 0), LSLAM_OK);
    assert_int_equal(lslam_runner_pending(x->r), 0);
    assert_true(lslam_runner_next_due(x->r) == INT64_MAX);
    assert_int_equal(lslam_runner_next(x->r, NULL), 0);
    assert_int_equal(lslam_runner_drain(x->r, NULL), 0);
}

static void window_zero_feeds_each_sample_at_once(void **state)
{
    fixture_t *x = *state;
    assert_int_equal(lslam_runner_init(x->r, x->f, 0), LSLAM_OK);
    int64_t t[4];
    uint8_t k[4];
    assert_int_equal(lslam_runner_push_odometry(x->r, 0, 1.0f, 0.0f), LSLAM_OK);
    assert_int_equal(run_due(x->r, t, k, 4), 1);
    assert_int_equal(k[0], LSLAM_SAMPLE_ODOMETRY);
    lslam_obs_t o = {5.0f, 0.1f, LSLAM_ID_UNKNOWN};
    assert_int_equal(lslam_runner_push_scan(x->r, 100000, &o, 1), LSLAM_OK);
    assert_int_equal(run_due(x->r, t, k, 4), 1);
    assert_int_equal(k[0], LSLAM_SAMPLE_SCAN);
    assert_int_equal(t[0], 100000);
    assert_int_equal(x->f->cnt.controls, 1);
    assert_int_equal(x->f->cnt.scans, 1);
    /* a sample older than the one fed is late: dropped, counted, nothing reaches the filter */
    assert_int_equal(lslam_runner_push_odometry(x->r, 50000, 1.0f, 0.0f), LSLAM_ERR_TIME);
    assert_int_equal(lslam_runner_counters(x->r)->late, 1);
    assert_int_equal(run_due(x->r, t, k, 4), 0);
    assert_int_equal(x->f->cnt.controls, 1);
    assert_int_equal(x->f->cnt.rejected_inputs, 0);
}

static void out_of_order_samples_are_fed_in_time_order(void **state)
{
    fixture_t *x = *state;
    assert_int_equal(lslam_runner_init(x->r, x->f, 60000), LSLAM_OK);
    lslam_obs_t o = {5.0f, 0.1f, LSLAM_ID_UNKNOWN};
    /* interleaved streams, each out of order by up to 50 ms: odometry 0, 25, 50 ... ms,
     * scans at 40 and 90 ms pushed late */
    assert_int_equal(lslam_runner_push_odometry(x->r, 25000, 1.0f, 0.0f), LSLAM_OK);
    assert_int_equal(lslam_runner_push_odometry(x->r, 0, 1.0f, 0.0f), LSLAM_OK);
    assert_int_equal(lslam_runner_push_odometry(x->r, 75000, 1.0f, 0.0f), LSLAM_OK);
    assert_int_equal(lslam_runner_push_scan(x->r, 40000, &o, 1), LSLAM_OK);
    assert_int_equal(lslam_runner_push_odometry(x->r, 50000, 1.0f, 0.0f), LSLAM_OK);
    assert_int_equal(lslam_runner_push_odometry(x->r, 100000, 1.0f, 0.0f), LSLAM_OK);
    assert_int_equal(lslam_runner_push_scan(x->r, 90000, &o, 1), LSLAM_OK);
    assert_int_equal(lslam_runner_push_odometry(x->r, 125000, 1.0f, 0.0f), LSLAM_OK);
    int64_t t[16];
    uint8_t k[16];
    /* newest 125 ms, window 60 ms: due up to 65 ms */
    int n = run_due(x->r, t, k, 16);
    assert_int_equal(n, 4);
    const int64_t want[4] = {0, 25000, 40000, 50000};
    for (int i = 0; i < 4; i++) assert_int_equal(t[i], want[i]);
    assert_int_equal(k[2], LSLAM_SAMPLE_SCAN);
    assert_int_equal(lslam_runner_pending(x->r), 4);
    assert_true(lslam_runner_next_due(x->r) == 75000 + 60000); /* the earliest held + the window */
    /* the clock moves the window without a new sample */
    lslam_runner_set_time(x->r, 150000);
    n = run_due(x->r, t, k, 16);
    assert_int_equal(n, 2); /* 75 and 90 ms */
    assert_int_equal(t[0], 75000);
    assert_int_equal(t[1], 90000);
    lslam_runner_set_time(x->r, 0); /* never backwards */
    assert_int_equal(run_due(x->r, t, k, 16), 0);
    /* the rest at the end of the drive */
    lslam_runner_event_t ev;
    n = 0;
    while (lslam_runner_drain(x->r, &ev) == 1) t[n++] = ev.t_us;
    assert_int_equal(n, 2);
    assert_int_equal(t[0], 100000);
    assert_int_equal(t[1], 125000);
    const lslam_runner_counters_t *c = lslam_runner_counters(x->r);
    assert_int_equal(c->odometry_fed, 6);
    assert_int_equal(c->scans_fed, 2);
    assert_int_equal(c->late + c->duplicates + c->full + c->forced + c->refused, 0);
    assert_int_equal(x->f->cnt.rejected_inputs, 0);
}

static void ties_keep_push_order(void **state)
{
    fixture_t *x = *state;
    assert_int_equal(lslam_runner_init(x->r, x->f, 1000), LSLAM_OK);
    lslam_obs_t o = {5.0f, 0.1f, LSLAM_ID_UNKNOWN};
    assert_int_equal(lslam_runner_push_scan(x->r, 10000, &o, 1), LSLAM_OK);
    assert_int_equal(lslam_runner_push_odometry(x->r, 10000, 2.0f, 0.0f), LSLAM_OK);
    assert_int_equal(lslam_runner_push_odometry(x->r, 10000, 3.0f, 0.0f), LSLAM_OK); /* same time, other value */
    lslam_runner_event_t ev;
    uint8_t k[3];
    int n = 0;
    while (lslam_runner_drain(x->r, &ev) == 1) k[n++] = ev.kind;
    assert_int_equal(n, 3);
    assert_int_equal(k[0], LSLAM_SAMPLE_SCAN);
    assert_int_equal(k[1], LSLAM_SAMPLE_ODOMETRY);
    assert_true(x->f->v_mps == 3.0f); /* the later push is the held control */
    /* a new sample at the time just fed is not late: it is fed too */
    assert_int_equal(lslam_runner_push_odometry(x->r, 10000, 4.0f, 0.0f), LSLAM_OK);
    assert_int_equal(lslam_runner_drain(x->r, &ev), 1);
    assert_int_equal(ev.status, LSLAM_OK);
    assert_true(x->f->v_mps == 4.0f);
    assert_int_equal(lslam_runner_counters(x->r)->late, 0);
}

static void duplicates_are_dropped_and_counted(void **state)
{
    fixture_t *x = *state;
    assert_int_equal(lslam_runner_init(x->r, x->f, 50000), LSLAM_OK);
    lslam_obs_t o[2] = {{5.0f, 0.1f, LSLAM_ID_UNKNOWN}, {7.0f, -0.2f, LSLAM_ID_UNKNOWN}};
    assert_int_equal(lslam_runner_push_odometry(x->r, 0, 1.0f, 0.01f), LSLAM_OK);
    assert_int_equal(lslam_runner_push_odometry(x->r, 0, 1.0f, 0.01f), LSLAM_ERR_DUPLICATE); /* held */
    assert_int_equal(lslam_runner_push_scan(x->r, 20000, o, 2), LSLAM_OK);
    assert_int_equal(lslam_runner_push_scan(x->r, 20000, o, 2), LSLAM_ERR_DUPLICATE); /* held */
    assert_int_equal(lslam_runner_push_scan(x->r, 20000, o, 1), LSLAM_OK);       /* another part */
    assert_int_equal(lslam_runner_counters(x->r)->duplicates, 2);
    while (lslam_runner_drain(x->r, NULL) == 1) {
    }
    /* repeats of samples already fed */
    assert_int_equal(lslam_runner_push_scan(x->r, 20000, o, 2), LSLAM_ERR_DUPLICATE);
    assert_int_equal(lslam_runner_push_scan(x->r, 20000, o, 1), LSLAM_ERR_DUPLICATE);
    assert_int_equal(lslam_runner_counters(x->r)->duplicates, 4);
    assert_int_equal(x->f->cnt.scans, 2);
    assert_int_equal(x->f->cnt.controls, 1);
}

/* the record of fed scan parts is per scan time: a part at a new time equal to one fed at an
 * earlier time is no duplicate (a robot standing still sees the same scene), and over more scans
 * than the record holds a re-sent part of the latest time is still caught */
static void the_fed_scan_record_is_per_time(void **state)
{
    fixture_t *x = *state;
    assert_int_equal(lslam_runner_init(x->r, x->f, 0), LSLAM_OK);
    const lslam_obs_t a = {5.0f, 0.1f, LSLAM_ID_UNKNOWN};
    const lslam_obs_t b = {7.0f, -0.2f, LSLAM_ID_UNKNOWN};
    assert_int_equal(lslam_runner_push_odometry(x->r, 0, 1.0f, 0.0f), LSLAM_OK);
    for (int k = 0; k < 6; k++) { /* six scans of the same scene, each then a second part */
        const int64_t t = 100000 * (int64_t)(k + 1);
        assert_int_equal(lslam_runner_push_scan(x->r, t, &a, 1), LSLAM_OK);
        assert_int_equal(lslam_runner_push_scan(x->r, t, &b, 1), LSLAM_OK);
        while (lslam_runner_next(x->r, NULL) == 1) {
        }
        assert_int_equal(lslam_runner_push_scan(x->r, t, &b, 1), LSLAM_ERR_DUPLICATE); /* re-sent */
    }
    /* a new time: its first part equal to the last time's second part */
    assert_int_equal(lslam_runner_push_scan(x->r, 800000, &b, 1), LSLAM_OK);
    while (lslam_runner_drain(x->r, NULL) == 1) {
    }
    assert_int_equal(lslam_runner_push_scan(x->r, 800000, &a, 1), LSLAM_OK); /* a's last time was 600 ms */
    while (lslam_runner_drain(x->r, NULL) == 1) {
    }
    assert_int_equal(lslam_runner_counters(x->r)->duplicates, 6);
    assert_int_equal(x->f->cnt.scans, 14);
}

static void a_full_queue_refuses_the_push_and_next_makes_room(void **state)
{
    fixture_t *x = *state;
    assert_int_equal(lslam_runner_init(x->r, x->f, INT64_MAX / 4), LSLAM_OK); /* nothing is ever due */
    for (int i = 0; i < LSLAM_RUNNER_ODOM; i++) {
        assert_int_equal(lslam_runner_push_odometry(x->r, (int64_t)i * 1000, 1.0f, 0.0f), LSLAM_OK);
    }
    assert_int_equal(lslam_runner_push_odometry(x->r, 999999, 1.0f, 0.0f), LSLAM_ERR_CAPACITY);
    assert_int_equal(lslam_runner_counters(x->r)->full, 1);
    lslam_runner_event_t ev;
    assert_int_equal(lslam_runner_next(x->r, &ev), 1); /* the earliest, early */
    assert_int_equal(ev.forced, 1);
    assert_int_equal(ev.t_us, 0);
    assert_int_equal(lslam_runner_next(x->r, &ev), 0); /* room now: nothing due */
    assert_int_equal(lslam_runner_push_odometry(x->r, 999999, 1.0f, 0.0f), LSLAM_OK);
    assert_int_equal(lslam_runner_counters(x->r)->forced, 1);
    int n = 0;
    int64_t last = -1;
    while (lslam_runner_drain(x->r, &ev) == 1) {
        assert_true(ev.t_us > last);
        last = ev.t_us;
        n++;
    }
    assert_int_equal(n, LSLAM_RUNNER_ODOM);
    /* scans likewise */
    lslam_obs_t o = {5.0f, 0.1f, LSLAM_ID_UNKNOWN};
    for (int i = 0; i < LSLAM_RUNNER_SCANS; i++) {
        assert_int_equal(lslam_runner_push_scan(x->r, 2000000 + (int64_t)i * 1000, &o, 1), LSLAM_OK);
    }
    assert_int_equal(lslam_runner_push_scan(x->r, 3000000, &o, 1), LSLAM_ERR_CAPACITY);
    assert_int_equal(lslam_runner_counters(x->r)->full, 2);
}

static void bad_pushes_and_refused_samples_are_counted(void **state)
{
    fixture_t *x = *state;
    assert_int_equal(lslam_runner_init(x->r, x->f, 0), LSLAM_OK);
    lslam_obs_t o[LSLAM_MAX_OBS + 1];
    memset(o, 0, sizeof(o));
    assert_int_equal(lslam_runner_push_scan(x->r, 0, NULL, 2), LSLAM_ERR_ARG);
    assert_int_equal(lslam_runner_push_scan(x->r, 0, o, LSLAM_MAX_OBS + 1), LSLAM_ERR_CAPACITY);
    assert_int_equal(lslam_runner_counters(x->r)->bad, 2);
    assert_int_equal(lslam_runner_push_odometry(NULL, 0, 1.0f, 0.0f), LSLAM_ERR_ARG);
    /* a value the filter refuses: the event carries its status, the runner counts it */
    assert_int_equal(lslam_runner_push_odometry(x->r, 0, NAN, 0.0f), LSLAM_OK);
    lslam_runner_event_t ev;
    assert_int_equal(lslam_runner_next(x->r, &ev), 1);
    assert_int_equal(ev.status, LSLAM_ERR_NUMERIC);
    assert_int_equal(lslam_runner_counters(x->r)->refused, 1);
    assert_int_equal(lslam_runner_counters(x->r)->odometry_fed, 0);
    o[0].range_m = 5.0f;
    o[0].id = LSLAM_ID_UNKNOWN;
    assert_int_equal(lslam_runner_push_scan(x->r, 10, o, 1), LSLAM_OK);
    assert_int_equal(lslam_runner_next(x->r, &ev), 1);
    assert_int_equal(ev.status, LSLAM_OK);
    assert_int_equal(ev.n_obs, 1);
}

/* a simulated drive pushed with each sample delayed by a random latency of up to 80 ms (so the
 * pushes are out of order) through a 100 ms window gives bit for bit the direct loop's filter */
static void a_shuffled_drive_equals_the_direct_loop(void **state)
{
    (void)state;
    sim_config_t c;
    char err[256];
    assert_int_equal(sim_scenario("planar-paper", NULL, NULL, &c, err, sizeof(err)), 0);
    c.laps = 1;
    drive_log_t g;
    assert_int_equal(sim_run(&c, 3, &g), 0);
    lslam_params_t p;
    lslam_params_default(&p, LSLAM_FILTER_LSLAM);
    p.n_particles = 8;
    p.vehicle = g.meta.vehicle;
    lslam_filter_t *a = new_filter();
    lslam_filter_t *b = new_filter();
    lslam_runner_t *r = calloc(1, sizeof(*r));
    const lslam_pose_t s0 = {(float)g.meta.start_x, (float)g.meta.start_y, (float)g.meta.start_phi};
    assert_int_equal(lslam_init(a, &p, &s0, 9), LSLAM_OK);
    assert_int_equal(lslam_init(b, &p, &s0, 9), LSLAM_OK);
    assert_int_equal(lslam_runner_init(r, b, 100000), LSLAM_OK);
    for (size_t i = 0; i < g.n_ev; i++) {
        const log_event_t *e = &g.ev[i];
        if (e->kind == 'C') assert_int_equal(lslam_control(a, e->t_us, e->v_mps, e->u1), LSLAM_OK);
        else assert_int_equal(lslam_observe(a, e->t_us, &g.obs[e->obs_first], e->n_obs, NULL), LSLAM_OK);
    }
    /* arrival order: time + latency (deterministic), a stable sort by arrival */
    const size_t n = g.n_ev;
    size_t *idx = malloc(n * sizeof(size_t));
    int64_t *arr = malloc(n * sizeof(int64_t));
    lslam_rng_t rng;
    lslam_rng_seed(&rng, 4);
    for (size_t i = 0; i < n; i++) {
        idx[i] = i;
        arr[i] = g.ev[i].t_us + (int64_t)(80000.0f * lslam_rng_uniform(&rng));
    }
    for (size_t i = 1; i < n; i++) { /* insertion sort: nearly sorted */
        const size_t v = idx[i];
        size_t j = i;
        while (j > 0 && arr[idx[j - 1]] > arr[v]) {
            idx[j] = idx[j - 1];
            j--;
        }
        idx[j] = v;
    }
    size_t out_of_order = 0;
    for (size_t i = 1; i < n; i++) out_of_order += g.ev[idx[i]].t_us < g.ev[idx[i - 1]].t_us;
    assert_true(out_of_order > 100); /* the test really reorders */
    for (size_t i = 0; i < n; i++) {
        const log_event_t *e = &g.ev[idx[i]];
        lslam_runner_set_time(r, arr[idx[i]] - 80000); /* the arrival clock, less the latency bound */
        if (e->kind == 'C') assert_int_equal(lslam_runner_push_odometry(r, e->t_us, e->v_mps, e->u1), LSLAM_OK);
        else assert_int_equal(lslam_runner_push_scan(r, e->t_us, &g.obs[e->obs_first], e->n_obs), LSLAM_OK);
        lslam_runner_event_t ev;
        while (lslam_runner_next(r, &ev) == 1) assert_int_equal(ev.status, LSLAM_OK);
    }
    while (lslam_runner_drain(r, NULL) == 1) {
    }
    const lslam_runner_counters_t *rc = lslam_runner_counters(r);
    assert_int_equal(rc->late + rc->duplicates + rc->full + rc->refused, 0);
    assert_int_equal(b->cnt.scans, a->cnt.scans);
    lslam_pose_t pa, pb;
    float ca[3], cb[3];
    assert_int_equal(lslam_estimate(a, &pa, ca), LSLAM_OK);
    assert_int_equal(lslam_estimate(b, &pb, cb), LSLAM_OK);
    assert_memory_equal(&pa, &pb, sizeof(pa));
    assert_memory_equal(ca, cb, sizeof(ca));
    assert_memory_equal(a->pf.logw, b->pf.logw, sizeof(a->pf.logw));
    free(idx);
    free(arr);
    free(r);
    free(a);
    free(b);
    log_free(&g);
    sim_config_free(&c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(init_checks_its_arguments, setup, teardown),
        cmocka_unit_test_setup_teardown(window_zero_feeds_each_sample_at_once, setup, teardown),
        cmocka_unit_test_setup_teardown(out_of_order_samples_are_fed_in_time_order, setup, teardown),
        cmocka_unit_test_setup_teardown(ties_keep_push_order, setup, teardown),
        cmocka_unit_test_setup_teardown(duplicates_are_dropped_and_counted, setup, teardown),
        cmocka_unit_test_setup_teardown(the_fed_scan_record_is_per_time, setup, teardown),
        cmocka_unit_test_setup_teardown(a_full_queue_refuses_the_push_and_next_makes_room, setup, teardown),
        cmocka_unit_test_setup_teardown(bad_pushes_and_refused_samples_are_counted, setup, teardown),
        cmocka_unit_test(a_shuffled_drive_equals_the_direct_loop),
    };
    return cmocka_run_group_tests_name("runner", tests, NULL, NULL);
}
