/* The runner: samples in any order within a latency window, fed to the filter in time order.
 * See include/lslam/runner.h. The queues' bookkeeping (src/runq.h: two queues of fixed slots,
 * each with an order array sorted by (time, push sequence); the earliest head of the two is fed
 * next) is written once here for both runners; the planar runner's face follows it, the 6-DoF
 * one's is runner3.c. */
#include "lslam/runner.h"

#include <string.h>

#include "runq.h"

_Static_assert(LSLAM_RUNNER_ODOM <= 255 && LSLAM_RUNNER_SCANS <= 255, "runner slots are uint8_t");
_Static_assert(LSLAM_MAX_OBS <= UINT16_MAX, "a scan's size is uint16_t");

/* ---- the queues (runq.h) ----------------------------------------------------------------- */

void lslam_runq_reset(lslam_runq_t *q, int64_t window_us)
{
    memset(&q->cnt, 0, sizeof(q->cnt));
    q->window_us = window_us;
    q->newest_us = INT64_MIN;
    q->fed_us = INT64_MIN;
    q->seq = 0u;
    q->n_odom = 0u;
    q->n_scan = 0u;
    for (unsigned i = 0; i < LSLAM_RUNNER_ODOM; i++) {
        q->odom_free[i] = (uint8_t)(LSLAM_RUNNER_ODOM - 1u - i);
    }
    for (unsigned i = 0; i < LSLAM_RUNNER_SCANS; i++) {
        q->scan_free[i] = (uint8_t)(LSLAM_RUNNER_SCANS - 1u - i);
    }
    q->have_odom_fed = 0u;
    q->have_scan_fed = 0u;
}

uint32_t lslam_runq_hash(const void *p, size_t bytes)
{
    const unsigned char *b = p;
    uint32_t h = 2166136261u;
    if (b == NULL) {
        return h; /* an empty scan part */
    }
    for (size_t i = 0; i < bytes; i++) {
        h ^= b[i];
        h *= 16777619u;
    }
    return h;
}

int lslam_runq_same_bits(const float *a, const float *b, size_t n)
{
    return n == 0u || memcmp(a, b, n * sizeof(float)) == 0;
}

int lslam_runq_late(lslam_runq_t *q, int64_t t_us)
{
    if (t_us < q->fed_us) {
        q->cnt.late++;
        return 1;
    }
    return 0;
}

void lslam_runq_note_time(lslam_runq_t *q, int64_t t_us)
{
    if (t_us > q->newest_us) {
        q->newest_us = t_us;
    }
}

int lslam_runq_scan_fed(lslam_runq_t *q, int64_t t_us, uint16_t n, uint32_t h)
{
    if (q->have_scan_fed == 0u || q->scan_fed_t_us != t_us) {
        return 0;
    }
    for (unsigned i = 0; i < q->n_scan_fed; i++) {
        if (q->scan_fed_n[i] == n && q->scan_fed_hash[i] == h) {
            q->cnt.duplicates++;
            return 1;
        }
    }
    return 0;
}

/* a slot's time and push sequence: each slot starts with them */
static int64_t time_of(const void *base, size_t stride, uint8_t slot)
{
    int64_t t;
    memcpy(&t, (const char *)base + stride * slot, sizeof(t));
    return t;
}

static uint32_t seq_of(const void *base, size_t stride, uint8_t slot)
{
    uint32_t q;
    memcpy(&q, (const char *)base + stride * slot + sizeof(int64_t), sizeof(q));
    return q;
}

/* the place of a sample at t_us in the order: after every held sample not later than it */
static unsigned q_place(const uint8_t *order, unsigned n, const void *base, size_t stride, int64_t t_us)
{
    unsigned pos = n;
    while (pos > 0u && time_of(base, stride, order[pos - 1u]) > t_us) {
        pos--;
    }
    return pos;
}

int lslam_runq_insert(lslam_runq_t *q, int scan, void *base_, size_t stride, int64_t t_us, lslam_runq_equal_fn equal,
                      const void *cand, lslam_status_t *st)
{
    uint8_t *order = scan ? q->scan_order : q->odom_order;
    uint8_t *free_slots = scan ? q->scan_free : q->odom_free;
    uint8_t *n = scan ? &q->n_scan : &q->n_odom;
    const unsigned cap = scan ? LSLAM_RUNNER_SCANS : LSLAM_RUNNER_ODOM;
    char *base = base_;
    /* from the end: samples mostly arrive in order; a duplicate has the same time */
    const unsigned pos = q_place(order, *n, base, stride, t_us);
    for (unsigned i = pos; i-- > 0u && time_of(base, stride, order[i]) == t_us;) {
        if (equal(base + stride * order[i], cand)) {
            q->cnt.duplicates++;
            *st = LSLAM_ERR_DUPLICATE;
            return -1;
        }
    }
    if (*n == cap) {
        q->cnt.full++;
        *st = LSLAM_ERR_CAPACITY;
        return -1;
    }
    /* take a free slot and put it at pos of the order */
    const uint8_t slot = free_slots[cap - 1u - *n];
    memmove(&order[pos + 1u], &order[pos], (size_t)(*n - pos));
    order[pos] = slot;
    (*n)++;
    const uint32_t sq = q->seq++;
    memcpy(base + stride * slot, &t_us, sizeof(t_us));
    memcpy(base + stride * slot + sizeof(int64_t), &sq, sizeof(sq));
    if (scan) {
        q->cnt.scans_in++;
    } else {
        q->cnt.odometry_in++;
    }
    lslam_runq_note_time(q, t_us);
    return slot;
}

int lslam_runq_head(lslam_runq_t *q, const lslam_runq_slots_t *s, int drain, int *scan, uint8_t *slot,
                    lslam_runner_event_t *e)
{
    if (q->n_odom == 0u && q->n_scan == 0u) {
        return 0;
    }
    const uint8_t so = q->n_odom ? q->odom_order[0] : 0u;
    const uint8_t ss = q->n_scan ? q->scan_order[0] : 0u;
    const int64_t to = q->n_odom ? time_of(s->odom, s->odom_stride, so) : 0;
    const int64_t ts = q->n_scan ? time_of(s->scan, s->scan_stride, ss) : 0;
    const int take_odom = q->n_odom != 0u &&
                          (q->n_scan == 0u || to < ts ||
                           (to == ts && seq_of(s->odom, s->odom_stride, so) < seq_of(s->scan, s->scan_stride, ss)));
    const int64_t t = take_odom ? to : ts;
    const int full = q->n_odom == LSLAM_RUNNER_ODOM || q->n_scan == LSLAM_RUNNER_SCANS;
    /* due: at least window_us older than the newest time (the difference in uint64_t: exact for
     * t <= newest_us, whatever the two values) */
    const int due = t <= q->newest_us && (uint64_t)q->newest_us - (uint64_t)t >= (uint64_t)q->window_us;
    if (!drain && !due && !full) {
        return 0;
    }
    memset(e, 0, sizeof(*e));
    e->t_us = t;
    e->forced = (uint8_t)(!drain && !due);
    e->kind = take_odom ? LSLAM_SAMPLE_ODOMETRY : LSLAM_SAMPLE_SCAN;
    *scan = !take_odom;
    *slot = take_odom ? so : ss;
    return 1;
}

void lslam_runq_fed(lslam_runq_t *q, int scan, const lslam_runner_event_t *e, uint16_t n, uint32_t h)
{
    q->cnt.forced += e->forced;
    if (scan) {
        if (q->have_scan_fed == 0u || q->scan_fed_t_us != e->t_us) {
            q->n_scan_fed = 0u;
        }
        const unsigned k = q->n_scan_fed < 4u ? q->n_scan_fed++ : 3u; /* the fifth part overwrites the fourth */
        q->scan_fed_t_us = e->t_us;
        q->scan_fed_n[k] = n;
        q->scan_fed_hash[k] = h;
        q->have_scan_fed = 1u;
        q->scan_free[LSLAM_RUNNER_SCANS - q->n_scan] = q->scan_order[0];
        q->n_scan--;
        memmove(&q->scan_order[0], &q->scan_order[1], q->n_scan);
        if (e->status == LSLAM_OK) {
            q->cnt.scans_fed++;
        }
    } else {
        q->have_odom_fed = 1u;
        q->odom_free[LSLAM_RUNNER_ODOM - q->n_odom] = q->odom_order[0];
        q->n_odom--;
        memmove(&q->odom_order[0], &q->odom_order[1], q->n_odom);
        if (e->status == LSLAM_OK) {
            q->cnt.odometry_fed++;
        }
    }
    if (e->status != LSLAM_OK) {
        q->cnt.refused++;
    }
    q->fed_us = e->t_us;
}

int64_t lslam_runq_next_due(const lslam_runq_t *q, const lslam_runq_slots_t *s)
{
    if (q->n_odom == 0u && q->n_scan == 0u) {
        return INT64_MAX;
    }
    int64_t t = INT64_MAX;
    if (q->n_odom) {
        t = time_of(s->odom, s->odom_stride, q->odom_order[0]);
    }
    if (q->n_scan) {
        const int64_t ts = time_of(s->scan, s->scan_stride, q->scan_order[0]);
        if (ts < t) {
            t = ts;
        }
    }
    return t > INT64_MAX - q->window_us ? INT64_MAX : t + q->window_us;
}

lslam_status_t lslam_runq_start(lslam_runq_t *q, uint32_t build_key, size_t bytes, size_t want, int have_filter,
                                int initialised, int64_t window_us)
{
    if (build_key != LSLAM_BUILD_KEY || bytes != want) {
        return LSLAM_ERR_BUILD;
    }
    if (q == NULL || !have_filter || window_us < 0) {
        return LSLAM_ERR_ARG;
    }
    if (!initialised) {
        return LSLAM_ERR_STATE;
    }
    lslam_runq_reset(q, window_us);
    return LSLAM_OK;
}

int lslam_runq_feed(lslam_runq_t *q, const lslam_runq_slots_t *s, int drain, lslam_runner_event_t *ev,
                    lslam_runq_feed_fn fn, void *face)
{
    lslam_runner_event_t e;
    int scan = 0;
    uint8_t slot = 0u;
    if (!lslam_runq_head(q, s, drain, &scan, &slot, &e)) {
        return 0;
    }
    uint16_t n = 0u;
    uint32_t h = 0u;
    fn(face, scan, slot, &e, &n, &h);
    lslam_runq_fed(q, scan, &e, n, h);
    if (ev != NULL) {
        *ev = e;
    }
    return 1;
}

/* ---- the planar face ------------------------------------------------------------------------ */

_Static_assert(offsetof(lslam_runner_odom_t, t_us) == 0 && offsetof(lslam_runner_odom_t, seq) == sizeof(int64_t),
               "a slot starts with its time and sequence");
_Static_assert(offsetof(lslam_runner_scan_t, t_us) == 0 && offsetof(lslam_runner_scan_t, seq) == sizeof(int64_t),
               "a slot starts with its time and sequence");

static lslam_runq_slots_t slots(const lslam_runner_t *r)
{
    const lslam_runq_slots_t s = {r->odom, sizeof(r->odom[0]), r->scan, sizeof(r->scan[0])};
    return s;
}

lslam_status_t lslam_runner_init_build(lslam_runner_t *r, lslam_filter_t *f, int64_t window_us, uint32_t build_key,
                                       size_t runner_bytes)
{
    const lslam_status_t st = lslam_runq_start(r != NULL ? &r->q : NULL, build_key, runner_bytes, sizeof(lslam_runner_t),
                                               f != NULL, f != NULL && f->initialised != 0u, window_us);
    if (st == LSLAM_OK && r != NULL) { /* (OK only for r non-NULL) */
        r->f = f;
    }
    return st;
}

static int odom_equal(const lslam_runner_odom_t *a, const lslam_runner_odom_t *b)
{
    return a->t_us == b->t_us && lslam_runq_same_bits(&a->v_mps, &b->v_mps, 1u) &&
           lslam_runq_same_bits(&a->u1, &b->u1, 1u) && a->aided == b->aided &&
           (a->aided == 0u || lslam_runq_same_bits(&a->phi_rad, &b->phi_rad, 1u));
}

static int odom_held_equal(const void *held, const void *cand)
{
    return odom_equal(held, cand);
}

static lslam_status_t push_odom(lslam_runner_t *r, int64_t t_us, float v, float s, float phi, uint8_t aided)
{
    if (r == NULL) {
        return LSLAM_ERR_ARG;
    }
    if (lslam_runq_late(&r->q, t_us)) {
        return LSLAM_ERR_TIME;
    }
    lslam_runner_odom_t in; /* every byte set, padding too: a held slot's bytes are its sample's (checkpoints) */
    memset(&in, 0, sizeof(in));
    in.t_us = t_us;
    in.v_mps = v;
    in.u1 = s;
    in.phi_rad = aided ? phi : 0.0f;
    in.aided = aided;
    if (r->q.have_odom_fed != 0u && odom_equal(&in, &r->odom_fed)) {
        r->q.cnt.duplicates++;
        return LSLAM_ERR_DUPLICATE;
    }
    lslam_status_t st = LSLAM_OK;
    const int slot = lslam_runq_insert(&r->q, 0, r->odom, sizeof(r->odom[0]), t_us, odom_held_equal, &in, &st);
    if (slot < 0) {
        return st;
    }
    const uint32_t seq = r->odom[slot].seq;
    r->odom[slot] = in;
    r->odom[slot].seq = seq;
    return LSLAM_OK;
}

lslam_status_t lslam_runner_push_odometry(lslam_runner_t *r, int64_t t_us, float v_mps, float u1)
{
    return push_odom(r, t_us, v_mps, u1, 0.0f, 0u);
}

lslam_status_t lslam_runner_push_odometry_aided(lslam_runner_t *r, int64_t t_us, float v_mps, float u1,
                                                float phi_rad)
{
    return push_odom(r, t_us, v_mps, u1, phi_rad, 1u);
}

typedef struct {
    int64_t t_us;
    const lslam_obs_t *obs;
    uint16_t n;
} scan_cand_t;

static int scan_held_equal(const void *held, const void *cand)
{
    const lslam_runner_scan_t *a = held;
    const scan_cand_t *c = cand;
    return a->t_us == c->t_us && a->n == c->n && (c->n == 0u || memcmp(a->obs, c->obs, sizeof(c->obs[0]) * c->n) == 0);
}

lslam_status_t lslam_runner_push_scan(lslam_runner_t *r, int64_t t_us, const lslam_obs_t *obs, uint16_t n)
{
    if (r == NULL) {
        return LSLAM_ERR_ARG;
    }
    if ((obs == NULL && n > 0u) || n > LSLAM_MAX_OBS) {
        r->q.cnt.bad++;
        return n > LSLAM_MAX_OBS ? LSLAM_ERR_CAPACITY : LSLAM_ERR_ARG; /* as lslam_observe() */
    }
    if (lslam_runq_late(&r->q, t_us)) {
        return LSLAM_ERR_TIME;
    }
    if (lslam_runq_scan_fed(&r->q, t_us, n, lslam_runq_hash(obs, sizeof(obs[0]) * n))) {
        return LSLAM_ERR_DUPLICATE;
    }
    const scan_cand_t cand = {t_us, obs, n};
    lslam_status_t st = LSLAM_OK;
    const int slot = lslam_runq_insert(&r->q, 1, r->scan, sizeof(r->scan[0]), t_us, scan_held_equal, &cand, &st);
    if (slot < 0) {
        return st;
    }
    lslam_runner_scan_t *sc = &r->scan[slot];
    sc->n = n;
    if (n > 0u) {
        memcpy(sc->obs, obs, sizeof(obs[0]) * n);
    }
    return LSLAM_OK;
}

void lslam_runner_set_time(lslam_runner_t *r, int64_t now_us)
{
    if (r != NULL) {
        lslam_runq_note_time(&r->q, now_us);
    }
}

int64_t lslam_runner_next_due(const lslam_runner_t *r)
{
    if (r == NULL) {
        return INT64_MAX;
    }
    const lslam_runq_slots_t sl = slots(r);
    return lslam_runq_next_due(&r->q, &sl);
}

uint16_t lslam_runner_pending(const lslam_runner_t *r)
{
    return r == NULL ? 0u : (uint16_t)(r->q.n_odom + r->q.n_scan);
}

const lslam_runner_counters_t *lslam_runner_counters(const lslam_runner_t *r)
{
    return r == NULL ? NULL : &r->q.cnt;
}

/* the face's part of feeding: the filter call */
static void feed_planar(void *face, int scan, uint8_t slot, lslam_runner_event_t *e, uint16_t *n, uint32_t *h)
{
    lslam_runner_t *r = face;
    if (!scan) {
        const lslam_runner_odom_t *o = &r->odom[slot];
        e->status = o->aided ? lslam_control_aided(r->f, e->t_us, o->v_mps, o->u1, o->phi_rad)
                             : lslam_control(r->f, e->t_us, o->v_mps, o->u1);
        r->odom_fed = *o;
    } else {
        const lslam_runner_scan_t *s = &r->scan[slot];
        e->n_obs = s->n;
        e->status = lslam_observe(r->f, e->t_us, s->obs, s->n, &e->rep);
        *n = s->n;
        *h = lslam_runq_hash(s->obs, sizeof(s->obs[0]) * s->n);
    }
}

int lslam_runner_next(lslam_runner_t *r, lslam_runner_event_t *ev)
{
    if (r == NULL) {
        return 0;
    }
    const lslam_runq_slots_t sl = slots(r);
    return lslam_runq_feed(&r->q, &sl, 0, ev, feed_planar, r);
}

int lslam_runner_drain(lslam_runner_t *r, lslam_runner_event_t *ev)
{
    if (r == NULL) {
        return 0;
    }
    const lslam_runq_slots_t sl = slots(r);
    return lslam_runq_feed(&r->q, &sl, 1, ev, feed_planar, r);
}
