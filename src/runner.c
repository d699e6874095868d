/* The runner: samples in any order within a latency window, fed to the filter in time order.
 * See include/lslam/runner.h. Two queues (odometry, scans) of fixed slots, each with an order
 * array sorted by (time, push sequence); the earliest head of the two is fed next. */
#include "lslam/runner.h"

#include <string.h>

_Static_assert(LSLAM_RUNNER_ODOM <= 255 && LSLAM_RUNNER_SCANS <= 255, "runner slots are uint8_t");
_Static_assert(LSLAM_MAX_OBS <= UINT16_MAX, "a scan's size is uint16_t");

lslam_status_t lslam_runner_init_build(lslam_runner_t *r, lslam_filter_t *f, int64_t window_us, uint32_t build_key,
                                       size_t runner_bytes)
{
    if (build_key != LSLAM_BUILD_KEY || runner_bytes != sizeof(lslam_runner_t)) {
        return LSLAM_ERR_BUILD;
    }
    if (r == NULL || f == NULL || window_us < 0) {
        return LSLAM_ERR_ARG;
    }
    if (f->initialised == 0u) {
        return LSLAM_ERR_STATE;
    }
    memset(&r->cnt, 0, sizeof(r->cnt));
    r->f = f;
    r->window_us = window_us;
    r->newest_us = INT64_MIN;
    r->fed_us = INT64_MIN;
    r->seq = 0u;
    r->n_odom = 0u;
    r->n_scan = 0u;
    for (unsigned i = 0; i < LSLAM_RUNNER_ODOM; i++) {
        r->odom_free[i] = (uint8_t)(LSLAM_RUNNER_ODOM - 1u - i);
    }
    for (unsigned i = 0; i < LSLAM_RUNNER_SCANS; i++) {
        r->scan_free[i] = (uint8_t)(LSLAM_RUNNER_SCANS - 1u - i);
    }
    r->have_odom_fed = 0u;
    r->have_scan_fed = 0u;
    return LSLAM_OK;
}

/* FNV-1a over the observations (the duplicate check of a scan already fed) */
static uint32_t obs_hash(const lslam_obs_t *obs, uint16_t n)
{
    uint32_t h = 2166136261u;
    for (uint16_t k = 0; k < n; k++) {
        uint32_t w[3];
        memcpy(&w[0], &obs[k].range_m, sizeof(w[0]));
        memcpy(&w[1], &obs[k].bearing_rad, sizeof(w[1]));
        w[2] = obs[k].id;
        for (int i = 0; i < 3; i++) {
            for (int b = 0; b < 4; b++) {
                h ^= (w[i] >> (8 * b)) & 0xFFu;
                h *= 16777619u;
            }
        }
    }
    return h;
}

/* the same bits (a duplicate is the same sample: -0 is not 0, a NaN equals itself) */
static int same_bits(float a, float b)
{
    uint32_t ua;
    uint32_t ub;
    memcpy(&ua, &a, sizeof(ua));
    memcpy(&ub, &b, sizeof(ub));
    return ua == ub;
}

static int odom_equal(const lslam_runner_odom_t *a, const lslam_runner_odom_t *b)
{
    return a->t_us == b->t_us && same_bits(a->v_mps, b->v_mps) && same_bits(a->u1, b->u1) &&
           a->aided == b->aided && (a->aided == 0u || same_bits(a->phi_rad, b->phi_rad));
}

/* a sample at t_us older than one already fed: late */
static int is_late(lslam_runner_t *r, int64_t t_us)
{
    if (t_us < r->fed_us) {
        r->cnt.late++;
        return 1;
    }
    return 0;
}

static void note_time(lslam_runner_t *r, int64_t t_us)
{
    if (t_us > r->newest_us) {
        r->newest_us = t_us;
    }
}

/* The two queues share these: slots of `cap` samples of `stride` bytes from `base`, each starting
 * with its int64_t time; order[0..n) the held slots by (time, push), free[0..cap-n) a stack. */
static int64_t time_of(const void *base, size_t stride, uint8_t slot)
{
    int64_t t;
    memcpy(&t, (const char *)base + stride * slot, sizeof(t));
    return t;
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

/* take a free slot and put it at pos of the order */
static uint8_t q_insert(uint8_t *order, const uint8_t *free_slots, uint8_t *n, unsigned cap, unsigned pos)
{
    const uint8_t slot = free_slots[cap - 1u - *n];
    memmove(&order[pos + 1u], &order[pos], (size_t)(*n - pos));
    order[pos] = slot;
    (*n)++;
    return slot;
}

/* release the earliest slot */
static void q_pop(uint8_t *order, uint8_t *free_slots, uint8_t *n, unsigned cap)
{
    free_slots[cap - *n] = order[0];
    (*n)--;
    memmove(&order[0], &order[1], *n);
}

/* does a held sample equal the one being pushed? */
typedef int (*q_equal_fn)(const void *held, const void *cand);

/* where a sample at t_us goes in the order; -1 (status in *st, counted) for a duplicate of a held
 * sample or a full queue */
static int q_admit(lslam_runner_t *r, const uint8_t *order, unsigned n, unsigned cap, const void *base, size_t stride,
                   int64_t t_us, q_equal_fn equal, const void *cand, lslam_status_t *st)
{
    /* from the end: samples mostly arrive in order; a duplicate has the same time */
    const unsigned pos = q_place(order, n, base, stride, t_us);
    for (unsigned i = pos; i-- > 0u && time_of(base, stride, order[i]) == t_us;) {
        if (equal((const char *)base + stride * order[i], cand)) {
            r->cnt.duplicates++;
            *st = LSLAM_ERR_DUPLICATE;
            return -1;
        }
    }
    if (n == cap) {
        r->cnt.full++;
        *st = LSLAM_ERR_CAPACITY;
        return -1;
    }
    return (int)pos;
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
    if (is_late(r, t_us)) {
        return LSLAM_ERR_TIME;
    }
    const lslam_runner_odom_t in = {t_us, 0u, v, s, aided ? phi : 0.0f, aided};
    if (r->have_odom_fed != 0u && odom_equal(&in, &r->odom_fed)) {
        r->cnt.duplicates++;
        return LSLAM_ERR_DUPLICATE;
    }
    lslam_status_t st = LSLAM_OK;
    const int pos = q_admit(r, r->odom_order, r->n_odom, LSLAM_RUNNER_ODOM, r->odom, sizeof(r->odom[0]), t_us,
                            odom_held_equal, &in, &st);
    if (pos < 0) {
        return st;
    }
    const uint8_t slot = q_insert(r->odom_order, r->odom_free, &r->n_odom, LSLAM_RUNNER_ODOM, (unsigned)pos);
    r->odom[slot] = in;
    r->odom[slot].seq = r->seq++;
    r->cnt.odometry_in++;
    note_time(r, t_us);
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
        r->cnt.bad++;
        return n > LSLAM_MAX_OBS ? LSLAM_ERR_CAPACITY : LSLAM_ERR_ARG; /* as lslam_observe() */
    }
    if (is_late(r, t_us)) {
        return LSLAM_ERR_TIME;
    }
    if (r->have_scan_fed != 0u && r->scan_fed_t_us == t_us) {
        const uint32_t h = obs_hash(obs, n);
        for (unsigned i = 0; i < r->n_scan_fed; i++) {
            if (r->scan_fed_n[i] == n && r->scan_fed_hash[i] == h) {
                r->cnt.duplicates++;
                return LSLAM_ERR_DUPLICATE;
            }
        }
    }
    const scan_cand_t cand = {t_us, obs, n};
    lslam_status_t st = LSLAM_OK;
    const int pos = q_admit(r, r->scan_order, r->n_scan, LSLAM_RUNNER_SCANS, r->scan, sizeof(r->scan[0]), t_us,
                            scan_held_equal, &cand, &st);
    if (pos < 0) {
        return st;
    }
    const uint8_t slot = q_insert(r->scan_order, r->scan_free, &r->n_scan, LSLAM_RUNNER_SCANS, (unsigned)pos);
    lslam_runner_scan_t *sc = &r->scan[slot];
    sc->t_us = t_us;
    sc->seq = r->seq++;
    sc->n = n;
    if (n > 0u) {
        memcpy(sc->obs, obs, sizeof(obs[0]) * n);
    }
    r->cnt.scans_in++;
    note_time(r, t_us);
    return LSLAM_OK;
}

void lslam_runner_set_time(lslam_runner_t *r, int64_t now_us)
{
    if (r != NULL) {
        note_time(r, now_us);
    }
}

int64_t lslam_runner_next_due(const lslam_runner_t *r)
{
    if (r == NULL || (r->n_odom == 0u && r->n_scan == 0u)) {
        return INT64_MAX;
    }
    int64_t t = INT64_MAX;
    if (r->n_odom) t = r->odom[r->odom_order[0]].t_us;
    if (r->n_scan && r->scan[r->scan_order[0]].t_us < t) t = r->scan[r->scan_order[0]].t_us;
    return t > INT64_MAX - r->window_us ? INT64_MAX : t + r->window_us;
}

uint16_t lslam_runner_pending(const lslam_runner_t *r)
{
    return r == NULL ? 0u : (uint16_t)(r->n_odom + r->n_scan);
}

const lslam_runner_counters_t *lslam_runner_counters(const lslam_runner_t *r)
{
    return r == NULL ? NULL : &r->cnt;
}

/* feed the earliest held sample; force: whatever the window */
static int feed(lslam_runner_t *r, lslam_runner_event_t *ev, int drain)
{
    if (r == NULL || (r->n_odom == 0u && r->n_scan == 0u)) {
        return 0;
    }
    const lslam_runner_odom_t *o = r->n_odom ? &r->odom[r->odom_order[0]] : NULL;
    const lslam_runner_scan_t *s = r->n_scan ? &r->scan[r->scan_order[0]] : NULL;
    const int take_odom = o != NULL && (s == NULL || o->t_us < s->t_us || (o->t_us == s->t_us && o->seq < s->seq));
    const int64_t t = take_odom ? o->t_us : s->t_us;
    const int full = r->n_odom == LSLAM_RUNNER_ODOM || r->n_scan == LSLAM_RUNNER_SCANS;
    /* due: at least window_us older than the newest time (the difference in uint64_t: exact for
     * t <= newest_us, whatever the two values) */
    const int due = t <= r->newest_us && (uint64_t)r->newest_us - (uint64_t)t >= (uint64_t)r->window_us;
    if (!drain && !due && !full) {
        return 0;
    }
    lslam_runner_event_t e;
    memset(&e, 0, sizeof(e));
    e.t_us = t;
    e.forced = (uint8_t)(!drain && !due);
    r->cnt.forced += e.forced;
    if (take_odom) {
        e.kind = LSLAM_SAMPLE_ODOMETRY;
        e.status = o->aided ? lslam_control_aided(r->f, t, o->v_mps, o->u1, o->phi_rad)
                            : lslam_control(r->f, t, o->v_mps, o->u1);
        r->odom_fed = *o;
        r->have_odom_fed = 1u;
        q_pop(r->odom_order, r->odom_free, &r->n_odom, LSLAM_RUNNER_ODOM);
        if (e.status == LSLAM_OK) {
            r->cnt.odometry_fed++;
        }
    } else {
        e.kind = LSLAM_SAMPLE_SCAN;
        e.n_obs = s->n;
        e.status = lslam_observe(r->f, t, s->obs, s->n, &e.rep);
        if (r->have_scan_fed == 0u || r->scan_fed_t_us != t) {
            r->n_scan_fed = 0u;
        }
        const unsigned slot = r->n_scan_fed < 4u ? r->n_scan_fed++ : 3u; /* the fifth part overwrites the fourth */
        r->scan_fed_t_us = t;
        r->scan_fed_n[slot] = s->n;
        r->scan_fed_hash[slot] = obs_hash(s->obs, s->n);
        r->have_scan_fed = 1u;
        q_pop(r->scan_order, r->scan_free, &r->n_scan, LSLAM_RUNNER_SCANS);
        if (e.status == LSLAM_OK) {
            r->cnt.scans_fed++;
        }
    }
    if (e.status != LSLAM_OK) {
        r->cnt.refused++;
    }
    r->fed_us = t;
    if (ev != NULL) {
        *ev = e;
    }
    return 1;
}

int lslam_runner_next(lslam_runner_t *r, lslam_runner_event_t *ev)
{
    return feed(r, ev, 0);
}

int lslam_runner_drain(lslam_runner_t *r, lslam_runner_event_t *ev)
{
    return feed(r, ev, 1);
}
