/* The runner's 6-DoF face (src/runner3.c over the queues of runner.c): a drive of controls and
 * scans - spherical and point scans, plain and aided controls - pushed in time order with no
 * window, or shuffled within the window, leaves the filter byte for byte as the direct loop of
 * lslam3_control / lslam3_observe calls does; duplicates (held or fed, controls and scan parts;
 * the same bytes as points and as spheres told apart), late, full and bad pushes are refused
 * with their status and counted as in the planar runner; the build key is checked. */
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
#include "lslam/runner3.h"

enum { STEPS = 120 };

/* one sample of the drive: a control (kind 0, aided 2) or a scan (1: spherical, 3: points) */
typedef struct {
    int kind;
    int64_t t_us;
    float u[6];
    float R[9];
    uint16_t n;
    lslam3_obs_t sph[8];
    lslam3_point_t pts[8];
} sample_t;

/* the ring of landmarks around a circling rigid body (helpers3.h's geometry), controls at 50 Hz
 * with every fifth aided by its true rotation, a scan every 0.2 s, every third one as points */
static int make_drive(sample_t *s)
{
    const float r = 3.0f, v = 0.5f, w = v / r;
    float p[3] = {k_p0[0], k_p0[1], k_p0[2]};
    float R[9];
    memcpy(R, k_R0, sizeof(R));
    int m = 0;
    for (int k = 0; k < STEPS; k++) {
        const int64_t t = (int64_t)k * 20000;
        sample_t *c = &s[m++];
        memset(c, 0, sizeof(*c));
        c->kind = k % 5 == 4 ? 2 : 0;
        c->t_us = t;
        const float u[6] = {v, 0.02f * sinf(0.1f * (float)k), 0.0f, 0.01f, 0.0f, w};
        memcpy(c->u, u, sizeof(u));
        memcpy(c->R, R, sizeof(R));
        if (k % 10 == 9) {
            sample_t *o = &s[m++];
            memset(o, 0, sizeof(*o));
            o->t_us = t;
            o->kind = (k / 10) % 3 == 2 ? 3 : 1;
            for (int j = 0; j < RING && o->n < 8; j++) {
                const float a = 6.2831853f * (float)j / RING;
                const float lm[3] = {k_p0[0] + 4.5f * cosf(a), k_p0[1] + r + 4.5f * sinf(a), k_p0[2] + 0.5f * (float)(j % 3)};
                const float dw[3] = {lm[0] - p[0], lm[1] - p[1], lm[2] - p[2]};
                float b[3];
                for (int i = 0; i < 3; i++) b[i] = R[i] * dw[0] + R[3 + i] * dw[1] + R[6 + i] * dw[2];
                const float rng = sqrtf(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
                const float az = atan2f(b[1], b[0]), el = atan2f(b[2], hypotf(b[0], b[1]));
                if (rng > 6.0f || fabsf(az) > 1.2f || fabsf(el) > 0.785f) continue;
                o->sph[o->n] = (lslam3_obs_t){rng, az, el, LSLAM_ID_UNKNOWN};
                o->pts[o->n] = (lslam3_point_t){{b[0], b[1], b[2]}, {0.01f, 0, 0, 0.01f, 0, 0.01f}, LSLAM_ID_UNKNOWN};
                o->n++;
            }
        }
        const float wb[3] = {0.01f, 0.0f, w};
        const float vb[3] = {v, 0.0f, 0.0f};
        (void)lslam_rigid_step(p, R, vb, wb, 0.02f);
    }
    return m;
}

static lslam3_filter_t *filter(void)
{
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.n_particles = 8;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 9), LSLAM_OK);
    return f;
}

static void direct(lslam3_filter_t *f, const sample_t *s)
{
    switch (s->kind) {
    case 0: assert_int_equal(lslam3_control(f, s->t_us, s->u), LSLAM_OK); break;
    case 2: assert_int_equal(lslam3_control_aided(f, s->t_us, s->u, s->R), LSLAM_OK); break;
    case 1: assert_int_equal(lslam3_observe(f, s->t_us, s->sph, s->n, NULL), LSLAM_OK); break;
    default: assert_int_equal(lslam3_observe_points(f, s->t_us, s->pts, s->n, NULL), LSLAM_OK); break;
    }
}

static lslam_status_t push(lslam3_runner_t *r, const sample_t *s)
{
    switch (s->kind) {
    case 0: return lslam3_runner_push_control(r, s->t_us, s->u);
    case 2: return lslam3_runner_push_control_aided(r, s->t_us, s->u, s->R);
    case 1: return lslam3_runner_push_scan(r, s->t_us, s->sph, s->n);
    default: return lslam3_runner_push_points(r, s->t_us, s->pts, s->n);
    }
}

/* every event fed OK, in time order */
static int feed_all(lslam3_runner_t *r, int drain, int64_t *last)
{
    lslam_runner_event_t ev;
    int fed = 0;
    while ((drain ? lslam3_runner_drain(r, &ev) : lslam3_runner_next(r, &ev)) == 1) {
        assert_int_equal(ev.status, LSLAM_OK);
        assert_true(ev.t_us >= *last);
        *last = ev.t_us;
        fed++;
    }
    return fed;
}

static void a_drive_through_the_runner_is_the_direct_loop(void **state)
{
    (void)state;
    sample_t *s = calloc(2 * STEPS, sizeof(sample_t));
    const int m = make_drive(s);
    lslam3_filter_t *a = filter();
    for (int i = 0; i < m; i++) direct(a, &s[i]);
    assert_true(lslam3_counters(a)->scans >= 10 && lslam3_counters(a)->new_landmarks > 0);
    for (int shuffled = 0; shuffled <= 1; shuffled++) {
        lslam3_filter_t *b = filter();
        lslam3_runner_t *r = calloc(1, sizeof(*r));
        const int64_t window = shuffled ? 100000 : 0;
        assert_int_equal(lslam3_runner_init(r, b, window), LSLAM_OK);
        /* shuffled: each block of 4 samples pushed back to front (within 80 ms < the window),
         * a scan stays after the control of its own time (ties keep push order) */
        int64_t last = INT64_MIN;
        for (int i = 0; i < m;) {
            int j = i + 1;
            while (j < m && j - i < 4) j++;
            if (shuffled) {
                for (int k = j - 1; k >= i; k--) {
                    const int tie_after = k > i && s[k - 1].t_us == s[k].t_us; /* a scan: its control first */
                    if (tie_after) {
                        assert_int_equal(push(r, &s[k - 1]), LSLAM_OK);
                        assert_int_equal(push(r, &s[k]), LSLAM_OK);
                        k--;
                    } else {
                        assert_int_equal(push(r, &s[k]), LSLAM_OK);
                    }
                }
            } else {
                for (int k = i; k < j; k++) assert_int_equal(push(r, &s[k]), LSLAM_OK);
            }
            feed_all(r, 0, &last);
            i = j;
        }
        feed_all(r, 1, &last);
        const lslam_runner_counters_t *c = lslam3_runner_counters(r);
        print_message("  %s: %u controls and %u scans fed, %u forced\n", shuffled ? "shuffled, 100 ms window" : "in order, no window",
                      c->odometry_fed, c->scans_fed, c->forced);
        assert_int_equal(c->odometry_fed + c->scans_fed, (uint32_t)m);
        assert_int_equal(c->late + c->duplicates + c->full + c->refused + c->bad, 0);
        assert_int_equal(lslam3_runner_pending(r), 0);
        assert_memory_equal(a, b, sizeof(*a)); /* the whole filter, scratch and all */
        free(b);
        free(r);
    }
    free(a);
    free(s);
}

/* a scan's event carries the filter's report of its step (spherical and point scans): the one the
 * direct call gives, field by field; a control's event a zero report */
static void the_event_carries_the_step_report(void **state)
{
    (void)state;
    sample_t *s = calloc(2 * STEPS, sizeof(sample_t));
    const int m = make_drive(s);
    lslam_step_report_t *want = calloc((size_t)m, sizeof(*want));
    lslam3_filter_t *a = filter();
    for (int i = 0; i < m; i++) {
        if (s[i].kind == 1) {
            assert_int_equal(lslam3_observe(a, s[i].t_us, s[i].sph, s[i].n, &want[i]), LSLAM_OK);
        } else if (s[i].kind == 3) {
            assert_int_equal(lslam3_observe_points(a, s[i].t_us, s[i].pts, s[i].n, &want[i]), LSLAM_OK);
        } else {
            direct(a, &s[i]);
        }
    }
    lslam3_filter_t *b = filter();
    lslam3_runner_t *r = calloc(1, sizeof(*r));
    assert_int_equal(lslam3_runner_init(r, b, 0), LSLAM_OK);
    int i = 0, sph = 0, pts = 0, new_seen = 0;
    for (int k = 0; k < m; k++) {
        assert_int_equal(push(r, &s[k]), LSLAM_OK);
        lslam_runner_event_t ev;
        while (lslam3_runner_next(r, &ev) == 1) {
            assert_int_equal(ev.status, LSLAM_OK);
            while (i < m && s[i].t_us < ev.t_us) i++;
            if (ev.kind == LSLAM_SAMPLE_SCAN) {
                while (s[i].kind != 1 && s[i].kind != 3) i++;
                const lslam_step_report_t *w = &want[i];
                assert_int_equal(ev.rep.n_obs, w->n_obs);
                assert_int_equal(ev.rep.resampled, w->resampled);
                assert_int_equal(ev.rep.faults, w->faults);
                assert_memory_equal(&ev.rep.ess, &w->ess, sizeof(float));
                assert_int_equal(ev.rep.matched, w->matched);
                assert_int_equal(ev.rep.new_landmarks, w->new_landmarks);
                assert_int_equal(ev.rep.ignored, w->ignored);
                new_seen += w->new_landmarks > 0u;
                if (s[i].kind == 1) sph++;
                else pts++;
                i++;
            } else {
                assert_int_equal(ev.rep.n_obs, 0);
                assert_int_equal(ev.rep.matched + ev.rep.new_landmarks, 0);
            }
        }
    }
    print_message("  %d spherical and %d point scans, %d with new landmarks: each event's report the direct call's\n",
                  sph, pts, new_seen);
    assert_true(sph >= 5 && pts >= 2 && new_seen > 0);
    free(a);
    free(b);
    free(r);
    free(want);
    free(s);
}

static void duplicates_late_full_and_bad_pushes_are_refused(void **state)
{
    (void)state;
    lslam3_filter_t *f = filter();
    lslam3_runner_t *r = calloc(1, sizeof(*r));
    const float u[6] = {0.5f, 0, 0, 0, 0, 0.1f};
    const float R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    lslam3_obs_t o[2] = {{2.0f, 0.1f, 0.0f, LSLAM_ID_UNKNOWN}, {3.0f, -0.2f, 0.1f, LSLAM_ID_UNKNOWN}};
    assert_int_equal(lslam3_runner_init_build(r, f, 0, LSLAM_BUILD_KEY, sizeof(*r) - 1u), LSLAM_ERR_BUILD);
    assert_int_equal(lslam3_runner_init_build(r, f, 0, LSLAM_BUILD_KEY ^ 1u, sizeof(*r)), LSLAM_ERR_BUILD);
    assert_int_equal(lslam3_runner_init(r, f, -1), LSLAM_ERR_ARG);
    lslam3_filter_t *g = new_filter3();
    assert_int_equal(lslam3_runner_init(r, g, 0), LSLAM_ERR_STATE);
    free(g);
    assert_int_equal(lslam3_runner_init(r, f, 1000000), LSLAM_OK); /* a long window: everything held */
    /* held duplicates */
    assert_int_equal(lslam3_runner_push_control(r, 0, u), LSLAM_OK);
    assert_int_equal(lslam3_runner_push_control(r, 0, u), LSLAM_ERR_DUPLICATE);
    assert_int_equal(lslam3_runner_push_control_aided(r, 0, u, R), LSLAM_OK); /* aided: another sample */
    assert_int_equal(lslam3_runner_push_control_aided(r, 0, u, R), LSLAM_ERR_DUPLICATE);
    assert_int_equal(lslam3_runner_push_scan(r, 100, o, 2), LSLAM_OK);
    assert_int_equal(lslam3_runner_push_scan(r, 100, o, 2), LSLAM_ERR_DUPLICATE);
    assert_int_equal(lslam3_runner_push_scan(r, 100, o, 1), LSLAM_OK); /* another part */
    /* the same 32 bytes as two points would be 80: a point scan of the same time is its own */
    lslam3_point_t pt = {{2.0f, 0.0f, 0.0f}, {0.01f, 0, 0, 0.01f, 0, 0.01f}, LSLAM_ID_UNKNOWN};
    assert_int_equal(lslam3_runner_push_points(r, 100, &pt, 1), LSLAM_OK);
    assert_int_equal(lslam3_runner_push_points(r, 100, &pt, 1), LSLAM_ERR_DUPLICATE);
    /* a spherical observation with the point's first 16 bytes is not the point */
    lslam3_obs_t same;
    memcpy(&same, &pt, sizeof(same));
    assert_int_equal(lslam3_runner_push_scan(r, 100, &same, 1), LSLAM_OK);
    /* bad */
    assert_int_equal(lslam3_runner_push_control(r, 200, NULL), LSLAM_ERR_ARG);
    assert_int_equal(lslam3_runner_push_control_aided(r, 200, u, NULL), LSLAM_ERR_ARG);
    assert_int_equal(lslam3_runner_push_scan(r, 200, NULL, 1), LSLAM_ERR_ARG);
    assert_int_equal(lslam3_runner_push_scan(r, 200, o, (uint16_t)(LSLAM3_MAX_OBS + 1)), LSLAM_ERR_CAPACITY);
    const lslam_runner_counters_t *c = lslam3_runner_counters(r);
    assert_int_equal(c->duplicates, 4);
    assert_int_equal(c->bad, 4);
    assert_int_equal(lslam3_runner_pending(r), 6);
    assert_int_equal(lslam3_runner_next_due(r), 1000000);
    /* fed: then a re-sent part and a re-sent control are duplicates, an older sample late */
    int64_t last = INT64_MIN;
    assert_int_equal(feed_all(r, 1, &last), 6);
    assert_int_equal(lslam3_runner_push_scan(r, 100, o, 1), LSLAM_ERR_DUPLICATE);
    assert_int_equal(lslam3_runner_push_points(r, 100, &pt, 1), LSLAM_ERR_DUPLICATE);
    assert_int_equal(lslam3_runner_push_scan(r, 100, o + 1, 1), LSLAM_OK); /* a new part at that time */
    assert_int_equal(lslam3_runner_push_control(r, 50, u), LSLAM_ERR_TIME);
    assert_int_equal(c->late, 1);
    assert_int_equal(c->duplicates, 6);
    /* the last control fed, sent again: a duplicate */
    assert_int_equal(lslam3_runner_push_control(r, 100, u), LSLAM_OK);
    assert_int_equal(feed_all(r, 1, &last), 2);
    assert_int_equal(lslam3_runner_push_control(r, 100, u), LSLAM_ERR_DUPLICATE);
    assert_int_equal(c->duplicates, 7);
    /* a full queue refuses, next feeds the earliest (forced) and makes room */
    int pushed = 0;
    lslam_status_t st = LSLAM_OK;
    for (int64_t t = 1000; st == LSLAM_OK; t += 1000) {
        const float ut[6] = {0.5f, 0, 0, 0, 0, (float)t * 1e-6f};
        st = lslam3_runner_push_control(r, t, ut);
        pushed += st == LSLAM_OK;
    }
    assert_int_equal(st, LSLAM_ERR_CAPACITY);
    assert_int_equal(pushed, LSLAM_RUNNER_ODOM);
    assert_int_equal(c->full, 1);
    lslam_runner_event_t ev;
    assert_int_equal(lslam3_runner_next(r, &ev), 1);
    assert_int_equal(ev.forced, 1);
    assert_int_equal(ev.kind, LSLAM_SAMPLE_ODOMETRY);
    assert_int_equal(ev.t_us, 1000); /* the earliest */
    assert_int_equal(lslam3_runner_push_control(r, 1000000, u), LSLAM_OK); /* room again */
    assert_int_equal(c->forced, 1);
    free(f);
    free(r);
}

/* ties in push order whatever the kind (a scan pushed before the control of its time is fed
 * first), controls that differ in any of their six values are two samples, the counters per
 * kind, a scan of exactly LSLAM3_MAX_OBS observations taken */
static void ties_values_and_counts(void **state)
{
    (void)state;
    lslam3_filter_t *f = filter();
    lslam3_runner_t *r = calloc(1, sizeof(*r));
    assert_int_equal(lslam3_runner_init(r, f, 1000000), LSLAM_OK);
    const float u[6] = {0.5f, 0, 0, 0, 0, 0.1f};
    lslam3_obs_t o[LSLAM3_MAX_OBS];
    for (int k = 0; k < LSLAM3_MAX_OBS; k++) o[k] = (lslam3_obs_t){2.0f + 0.1f * (float)k, -0.5f + 0.03f * (float)k, 0.1f, LSLAM_ID_UNKNOWN};
    assert_int_equal(lslam3_runner_push_control(r, 0, u), LSLAM_OK);
    assert_int_equal(lslam3_runner_push_scan(r, 100, o, LSLAM3_MAX_OBS), LSLAM_OK);
    assert_int_equal(lslam3_runner_push_control(r, 100, u), LSLAM_OK);
    for (int c = 0; c < 6; c++) { /* each value alone makes another control */
        float v[6];
        memcpy(v, u, sizeof(v));
        v[c] += 0.01f;
        assert_int_equal(lslam3_runner_push_control(r, 100, v), LSLAM_OK);
    }
    const lslam_runner_counters_t *cn = lslam3_runner_counters(r);
    assert_int_equal(cn->odometry_in, 8);
    assert_int_equal(cn->scans_in, 1);
    assert_int_equal(cn->duplicates + cn->bad, 0);
    lslam_runner_event_t ev;
    assert_int_equal(lslam3_runner_drain(r, &ev), 1);
    assert_int_equal(ev.kind, LSLAM_SAMPLE_ODOMETRY);
    assert_int_equal(lslam3_runner_drain(r, &ev), 1);
    assert_int_equal(ev.kind, LSLAM_SAMPLE_SCAN); /* pushed before the controls of its time */
    assert_int_equal(ev.n_obs, LSLAM3_MAX_OBS);
    assert_int_equal(ev.status, LSLAM_OK);
    for (int k = 0; k < 7; k++) {
        assert_int_equal(lslam3_runner_drain(r, &ev), 1);
        assert_int_equal(ev.kind, LSLAM_SAMPLE_ODOMETRY);
    }
    assert_int_equal(lslam3_runner_drain(r, &ev), 0);
    assert_int_equal(cn->odometry_fed, 8);
    assert_int_equal(cn->scans_fed, 1);
    free(f);
    free(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_drive_through_the_runner_is_the_direct_loop),
        cmocka_unit_test(the_event_carries_the_step_report),
        cmocka_unit_test(duplicates_late_full_and_bad_pushes_are_refused),
        cmocka_unit_test(ties_values_and_counts),
    };
    return cmocka_run_group_tests_name("runner3", tests, NULL, NULL);
}
