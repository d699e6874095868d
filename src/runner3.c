/* The runner's 6-DoF face (include/lslam/runner3.h): its slots and its filter calls; the queues
 * are the planar runner's (src/runq.h, runner.c). */
#include "lslam/runner3.h"

#include <string.h>

#include "runq.h"

_Static_assert(LSLAM3_MAX_OBS <= UINT16_MAX, "a scan's size is uint16_t");
_Static_assert(offsetof(lslam3_runner_control_t, t_us) == 0 &&
                   offsetof(lslam3_runner_control_t, seq) == sizeof(int64_t),
               "a slot starts with its time and sequence");
_Static_assert(offsetof(lslam3_runner_scan_t, t_us) == 0 && offsetof(lslam3_runner_scan_t, seq) == sizeof(int64_t),
               "a slot starts with its time and sequence");

static lslam_runq_slots_t slots(const lslam3_runner_t *r)
{
    const lslam_runq_slots_t s = {r->ctl, sizeof(r->ctl[0]), r->scan, sizeof(r->scan[0])};
    return s;
}

lslam_status_t lslam3_runner_init_build(lslam3_runner_t *r, lslam3_filter_t *f, int64_t window_us, uint32_t build_key,
                                        size_t runner_bytes)
{
    const lslam_status_t st = lslam_runq_start(r != NULL ? &r->q : NULL, build_key, runner_bytes, sizeof(lslam3_runner_t),
                                               f != NULL, f != NULL && f->initialised != 0u, window_us);
    if (st == LSLAM_OK && r != NULL) { /* (OK only for r non-NULL) */
        r->f = f;
    }
    return st;
}

/* the same control: time, values and rotation to the bit */
static int ctl_equal(const lslam3_runner_control_t *a, const lslam3_runner_control_t *b)
{
    return a->t_us == b->t_us && a->aided == b->aided && lslam_runq_same_bits(a->u, b->u, 6u) &&
           (a->aided == 0u || lslam_runq_same_bits(a->R, b->R, 9u));
}

static int ctl_held_equal(const void *held, const void *cand)
{
    return ctl_equal(held, cand);
}

static lslam_status_t push_ctl(lslam3_runner_t *r, int64_t t_us, const float u[6], const float *R)
{
    if (r == NULL || u == NULL) {
        if (r != NULL) {
            r->q.cnt.bad++;
        }
        return LSLAM_ERR_ARG;
    }
    if (lslam_runq_late(&r->q, t_us)) {
        return LSLAM_ERR_TIME;
    }
    lslam3_runner_control_t in;
    memset(&in, 0, sizeof(in));
    in.t_us = t_us;
    in.aided = (uint8_t)(R != NULL);
    memcpy(in.u, u, sizeof(in.u));
    if (R != NULL) {
        memcpy(in.R, R, sizeof(in.R));
    }
    if (r->q.have_odom_fed != 0u && ctl_equal(&in, &r->ctl_fed)) {
        r->q.cnt.duplicates++;
        return LSLAM_ERR_DUPLICATE;
    }
    lslam_status_t st = LSLAM_OK;
    const int slot = lslam_runq_insert(&r->q, 0, r->ctl, sizeof(r->ctl[0]), t_us, ctl_held_equal, &in, &st);
    if (slot < 0) {
        return st;
    }
    in.seq = r->ctl[slot].seq;
    r->ctl[slot] = in;
    return LSLAM_OK;
}

lslam_status_t lslam3_runner_push_control(lslam3_runner_t *r, int64_t t_us, const float u[6])
{
    return push_ctl(r, t_us, u, NULL);
}

lslam_status_t lslam3_runner_push_control_aided(lslam3_runner_t *r, int64_t t_us, const float u[6],
                                                const float R_given[9])
{
    if (R_given == NULL) {
        if (r != NULL) {
            r->q.cnt.bad++;
        }
        return LSLAM_ERR_ARG;
    }
    return push_ctl(r, t_us, u, R_given);
}

typedef struct {
    int64_t t_us;
    const void *z;
    size_t bytes;
    uint16_t n;
    uint8_t points;
} scan_cand_t;

static int scan_held_equal(const void *held, const void *cand)
{
    const lslam3_runner_scan_t *a = held;
    const scan_cand_t *c = cand;
    return a->t_us == c->t_us && a->n == c->n && a->points == c->points &&
           (c->bytes == 0u || memcmp(&a->z, c->z, c->bytes) == 0);
}

/* a scan part's record: its points flag with its observations' bytes */
static uint32_t scan_hash(const void *z, size_t bytes, uint8_t points)
{
    return lslam_runq_hash(z, bytes) ^ (points ? 0x9e3779b9u : 0u);
}

static lslam_status_t push_scan(lslam3_runner_t *r, int64_t t_us, const void *z, size_t elem, uint16_t n,
                                uint8_t points)
{
    if (r == NULL) {
        return LSLAM_ERR_ARG;
    }
    if ((z == NULL && n > 0u) || n > LSLAM3_MAX_OBS) {
        r->q.cnt.bad++;
        return n > LSLAM3_MAX_OBS ? LSLAM_ERR_CAPACITY : LSLAM_ERR_ARG; /* as lslam3_observe() */
    }
    if (lslam_runq_late(&r->q, t_us)) {
        return LSLAM_ERR_TIME;
    }
    const size_t bytes = elem * n;
    if (lslam_runq_scan_fed(&r->q, t_us, n, scan_hash(z, bytes, points))) {
        return LSLAM_ERR_DUPLICATE;
    }
    const scan_cand_t cand = {t_us, z, bytes, n, points};
    lslam_status_t st = LSLAM_OK;
    const int slot = lslam_runq_insert(&r->q, 1, r->scan, sizeof(r->scan[0]), t_us, scan_held_equal, &cand, &st);
    if (slot < 0) {
        return st;
    }
    lslam3_runner_scan_t *sc = &r->scan[slot];
    sc->n = n;
    sc->points = points;
    if (bytes > 0u) {
        memcpy(&sc->z, z, bytes);
    }
    return LSLAM_OK;
}

lslam_status_t lslam3_runner_push_scan(lslam3_runner_t *r, int64_t t_us, const lslam3_obs_t *obs, uint16_t n)
{
    return push_scan(r, t_us, obs, sizeof(lslam3_obs_t), n, 0u);
}

lslam_status_t lslam3_runner_push_points(lslam3_runner_t *r, int64_t t_us, const lslam3_point_t *pts, uint16_t n)
{
    return push_scan(r, t_us, pts, sizeof(lslam3_point_t), n, 1u);
}

void lslam3_runner_set_time(lslam3_runner_t *r, int64_t now_us)
{
    if (r != NULL) {
        lslam_runq_note_time(&r->q, now_us);
    }
}

int64_t lslam3_runner_next_due(const lslam3_runner_t *r)
{
    if (r == NULL) {
        return INT64_MAX;
    }
    const lslam_runq_slots_t sl = slots(r);
    return lslam_runq_next_due(&r->q, &sl);
}

uint16_t lslam3_runner_pending(const lslam3_runner_t *r)
{
    return r == NULL ? 0u : (uint16_t)(r->q.n_odom + r->q.n_scan);
}

const lslam_runner_counters_t *lslam3_runner_counters(const lslam3_runner_t *r)
{
    return r == NULL ? NULL : &r->q.cnt;
}

/* the face's part of feeding: the filter call */
static void feed_6dof(void *face, int scan, uint8_t slot, lslam_runner_event_t *e, uint16_t *n, uint32_t *h)
{
    lslam3_runner_t *r = face;
    if (!scan) {
        const lslam3_runner_control_t *c = &r->ctl[slot];
        e->status = c->aided ? lslam3_control_aided(r->f, e->t_us, c->u, c->R) : lslam3_control(r->f, e->t_us, c->u);
        r->ctl_fed = *c;
    } else {
        const lslam3_runner_scan_t *s = &r->scan[slot];
        e->n_obs = s->n;
        e->status = s->points ? lslam3_observe_points(r->f, e->t_us, s->z.pts, s->n, &e->rep)
                              : lslam3_observe(r->f, e->t_us, s->z.sph, s->n, &e->rep);
        *n = s->n;
        *h = scan_hash(&s->z, (s->points ? sizeof(lslam3_point_t) : sizeof(lslam3_obs_t)) * s->n, s->points);
    }
}

int lslam3_runner_next(lslam3_runner_t *r, lslam_runner_event_t *ev)
{
    if (r == NULL) {
        return 0;
    }
    const lslam_runq_slots_t sl = slots(r);
    return lslam_runq_feed(&r->q, &sl, 0, ev, feed_6dof, r);
}

int lslam3_runner_drain(lslam3_runner_t *r, lslam_runner_event_t *ev)
{
    if (r == NULL) {
        return 0;
    }
    const lslam_runq_slots_t sl = slots(r);
    return lslam_runq_feed(&r->q, &sl, 1, ev, feed_6dof, r);
}
