/* A checkpoint of the whole filter (include/lslam/checkpoint.h): one framing for both
 * dimensions over a description of the state's layout; the kind's function table set again from
 * the restored kind. */
#include "lslam/checkpoint.h"

#include <stddef.h>
#include <string.h>

#include "bytes.h"
#include "internal.h"
#include "internal3.h"

static const uint8_t k_magic[4] = {'L', 'S', 'C', 'K'};

/* the layout of a dimension's state (what: 0 a filter, 1 its runner): its size, the part before
 * the particles (a runner: all of it, one "particle" of 0 bytes), one particle, and where the
 * pointer lies (the kind's function table, the runner's filter: zeroed in the payload) */
typedef struct {
    uint8_t dim, what;
    size_t state, head, particle, variant_at, variant_bytes;
} layout_t;

static const layout_t k_planar = {2u, 0u, sizeof(lslam_filter_t), offsetof(lslam_filter_t, particle),
                                  sizeof(lslam_particle_t), offsetof(lslam_filter_t, variant),
                                  sizeof(const lslam_variant_t *)};
static const layout_t k_6dof = {3u, 0u, sizeof(lslam3_filter_t), offsetof(lslam3_filter_t, particle),
                                sizeof(lslam3_particle_t), offsetof(lslam3_filter_t, variant),
                                sizeof(const lslam3_variant_t *)};
static const layout_t k_runner = {2u, 1u, sizeof(lslam_runner_t), sizeof(lslam_runner_t), 0u,
                                  offsetof(lslam_runner_t, f), sizeof(lslam_filter_t *)};
static const layout_t k_runner3 = {3u, 1u, sizeof(lslam3_runner_t), sizeof(lslam3_runner_t), 0u,
                                   offsetof(lslam3_runner_t, f), sizeof(lslam3_filter_t *)};

static size_t payload_bytes(const layout_t *L, uint16_t n)
{
    return L->head + (size_t)n * L->particle;
}

static size_t bytes_of(const layout_t *L, uint16_t n)
{
    return LSLAM_CKPT_HEADER_BYTES + payload_bytes(L, n);
}

static lslam_status_t write_ckpt(const layout_t *L, const void *state, uint16_t n, uint8_t *buf, size_t cap,
                                 size_t *len)
{
    const size_t need = bytes_of(L, n);
    if (cap < need) {
        return LSLAM_ERR_CAPACITY;
    }
    uint8_t *h = buf;
    memset(h, 0, LSLAM_CKPT_HEADER_BYTES);
    memcpy(h, k_magic, sizeof(k_magic));
    put_u16(h + 4, (uint16_t)LSLAM_CKPT_FORMAT);
    h[6] = L->dim;
    h[7] = L->what;
    put_u32(h + 8, (uint32_t)LSLAM_BUILD_KEY);
    put_u32(h + 12, (uint32_t)L->state);
    put_u32(h + 16, (uint32_t)L->head);
    put_u32(h + 20, (uint32_t)L->particle);
    put_u16(h + 24, n);
    uint8_t *p = buf + LSLAM_CKPT_HEADER_BYTES;
    memcpy(p, state, payload_bytes(L, n)); /* the head and the particles in use are contiguous */
    memset(p + L->variant_at, 0, L->variant_bytes);
    const uint32_t crc = lslam_crc_update(0xFFFFFFFFu, buf, need) ^ 0xFFFFFFFFu;
    put_u32(h + 28, crc);
    if (len != NULL) {
        *len = need;
    }
    return LSLAM_OK;
}

static lslam_status_t refuse(lslam_ckpt_error_t *why, lslam_ckpt_error_t e)
{
    if (why != NULL) {
        *why = e;
    }
    return e == LSLAM_CKPT_BUILD ? LSLAM_ERR_BUILD : LSLAM_ERR_NUMERIC;
}

/* the header's rules and the CRC; *n the particles written */
static lslam_status_t check_ckpt(const layout_t *L, const uint8_t *buf, size_t len, uint16_t *n,
                                 lslam_ckpt_error_t *why)
{
    if (len < LSLAM_CKPT_HEADER_BYTES) {
        return refuse(why, memcmp(buf, k_magic, len < 4u ? len : 4u) == 0 ? LSLAM_CKPT_TRUNCATED : LSLAM_CKPT_MAGIC);
    }
    if (memcmp(buf, k_magic, sizeof(k_magic)) != 0) {
        return refuse(why, LSLAM_CKPT_MAGIC);
    }
    if (get_u16(buf + 4) != LSLAM_CKPT_FORMAT) {
        return refuse(why, LSLAM_CKPT_VERSION);
    }
    if (buf[6] != L->dim || buf[7] != L->what) {
        return refuse(why, LSLAM_CKPT_KIND);
    }
    if (get_u32(buf + 8) != (uint32_t)LSLAM_BUILD_KEY || get_u32(buf + 12) != (uint32_t)L->state ||
        get_u32(buf + 16) != (uint32_t)L->head || get_u32(buf + 20) != (uint32_t)L->particle) {
        return refuse(why, LSLAM_CKPT_BUILD);
    }
    *n = get_u16(buf + 24);
    if (*n == 0u || *n > LSLAM_MAX_PARTICLES) {
        return refuse(why, LSLAM_CKPT_STATE);
    }
    const size_t need = bytes_of(L, *n);
    if (len < need) {
        return refuse(why, LSLAM_CKPT_TRUNCATED);
    }
    if (len > need) {
        return refuse(why, LSLAM_CKPT_SIZE);
    }
    uint32_t c = lslam_crc_update(0xFFFFFFFFu, buf, 28u);
    static const uint8_t zero[4] = {0u, 0u, 0u, 0u};
    c = lslam_crc_update(c, zero, 4u);
    c = lslam_crc_update(c, buf + LSLAM_CKPT_HEADER_BYTES, need - LSLAM_CKPT_HEADER_BYTES) ^ 0xFFFFFFFFu;
    if (c != get_u32(buf + 28)) {
        return refuse(why, LSLAM_CKPT_CRC);
    }
    return LSLAM_OK;
}

size_t lslam_checkpoint_bytes(const lslam_filter_t *f)
{
    return f != NULL && f->initialised != 0u ? bytes_of(&k_planar, f->prm.n_particles) : 0u;
}

size_t lslam3_checkpoint_bytes(const lslam3_filter_t *f)
{
    return f != NULL && f->initialised != 0u ? bytes_of(&k_6dof, f->prm.n_particles) : 0u;
}

lslam_status_t lslam_checkpoint_write(const lslam_filter_t *f, uint8_t *buf, size_t cap, size_t *len)
{
    if (f == NULL || buf == NULL || f->initialised == 0u) {
        return LSLAM_ERR_ARG;
    }
    return write_ckpt(&k_planar, f, f->prm.n_particles, buf, cap, len);
}

lslam_status_t lslam3_checkpoint_write(const lslam3_filter_t *f, uint8_t *buf, size_t cap, size_t *len)
{
    if (f == NULL || buf == NULL || f->initialised == 0u) {
        return LSLAM_ERR_ARG;
    }
    return write_ckpt(&k_6dof, f, f->prm.n_particles, buf, cap, len);
}

/* a dimension's parameters in the payload: 1 when the filter can run them with n particles */
typedef int (*params_ok_fn)(const uint8_t *payload, uint16_t n);

static int planar_ok(const uint8_t *p, uint16_t n)
{
    lslam_params_t prm;
    memcpy(&prm, p + offsetof(lslam_filter_t, prm), sizeof(prm));
    return prm.n_particles == n && lslam_params_check(&prm, NULL) == LSLAM_OK;
}

static int sixdof_ok(const uint8_t *p, uint16_t n)
{
    lslam3_params_t prm;
    memcpy(&prm, p + offsetof(lslam3_filter_t, prm), sizeof(prm));
    return prm.n_particles == n && lslam3_params_check(&prm, NULL) == LSLAM_OK;
}

/* the header, the CRC and the state's parameters checked, then the state copied into f (nothing
 * written before); the kind's function table is set by the caller */
static lslam_status_t restore(const layout_t *L, size_t init_at, size_t pf_at, params_ok_fn ok, void *f,
                              const uint8_t *buf, size_t len, lslam_ckpt_error_t *why)
{
    if (f == NULL || buf == NULL) {
        return LSLAM_ERR_ARG;
    }
    uint16_t n = 0;
    const lslam_status_t st = check_ckpt(L, buf, len, &n, why);
    if (st != LSLAM_OK) {
        return st;
    }
    const uint8_t *p = buf + LSLAM_CKPT_HEADER_BYTES;
    uint8_t init;
    memcpy(&init, p + init_at, sizeof(init));
    uint16_t pf_n;
    memcpy(&pf_n, p + pf_at + offsetof(lslam_pf_t, n), sizeof(pf_n));
    if (init != 1u || pf_n != n || !ok(p, n)) {
        return refuse(why, LSLAM_CKPT_STATE);
    }
    memcpy(f, p, payload_bytes(L, n));
    if (why != NULL) {
        *why = LSLAM_CKPT_OK;
    }
    return LSLAM_OK;
}

lslam_status_t lslam_checkpoint_restore(lslam_filter_t *f, const uint8_t *buf, size_t len, lslam_ckpt_error_t *why)
{
    const lslam_status_t st = restore(&k_planar, offsetof(lslam_filter_t, initialised), offsetof(lslam_filter_t, pf),
                                      planar_ok, f, buf, len, why);
    if (st == LSLAM_OK) {
        f->variant = lslam_variant_of(f->prm.kind);
    }
    return st;
}

lslam_status_t lslam3_checkpoint_restore(lslam3_filter_t *f, const uint8_t *buf, size_t len, lslam_ckpt_error_t *why)
{
    const lslam_status_t st = restore(&k_6dof, offsetof(lslam3_filter_t, initialised), offsetof(lslam3_filter_t, pf),
                                      sixdof_ok, f, buf, len, why);
    if (st == LSLAM_OK) {
        f->variant = lslam3_variant_of(f->prm.kind);
    }
    return st;
}

/* ---- the runner's (its held samples, clock, duplicate record, counters) ------------------- */

size_t lslam_runner_checkpoint_bytes(void)
{
    return bytes_of(&k_runner, 1u);
}

size_t lslam3_runner_checkpoint_bytes(void)
{
    return bytes_of(&k_runner3, 1u);
}

lslam_status_t lslam_runner_checkpoint_write(const lslam_runner_t *r, uint8_t *buf, size_t cap, size_t *len)
{
    if (r == NULL || buf == NULL || r->f == NULL) {
        return LSLAM_ERR_ARG;
    }
    return write_ckpt(&k_runner, r, 1u, buf, cap, len);
}

lslam_status_t lslam3_runner_checkpoint_write(const lslam3_runner_t *r, uint8_t *buf, size_t cap, size_t *len)
{
    if (r == NULL || buf == NULL || r->f == NULL) {
        return LSLAM_ERR_ARG;
    }
    return write_ckpt(&k_runner3, r, 1u, buf, cap, len);
}

/* the queues' bookkeeping a runner can go on with: counts within the capacities, every held
 * slot's index in range and each slot held or free once */
static int runq_ok(const uint8_t *p)
{
    lslam_runq_t q;
    memcpy(&q, p, sizeof(q)); /* the runq is each runner's first member */
    if (q.window_us < 0 || q.n_odom > LSLAM_RUNNER_ODOM || q.n_scan > LSLAM_RUNNER_SCANS) {
        return 0;
    }
    uint8_t seen_o[LSLAM_RUNNER_ODOM], seen_s[LSLAM_RUNNER_SCANS];
    memset(seen_o, 0, sizeof(seen_o));
    memset(seen_s, 0, sizeof(seen_s));
    for (int i = 0; i < LSLAM_RUNNER_ODOM; i++) {
        const uint8_t k = i < q.n_odom ? q.odom_order[i] : q.odom_free[i - q.n_odom];
        if (k >= LSLAM_RUNNER_ODOM || seen_o[k]++ != 0u) {
            return 0;
        }
    }
    for (int i = 0; i < LSLAM_RUNNER_SCANS; i++) {
        const uint8_t k = i < q.n_scan ? q.scan_order[i] : q.scan_free[i - q.n_scan];
        if (k >= LSLAM_RUNNER_SCANS || seen_s[k]++ != 0u) {
            return 0;
        }
    }
    return 1;
}

/* a runner restored onto filter f (initialised): header, CRC and queues checked first */
static lslam_status_t restore_runner(const layout_t *L, void *r, const void *f, int f_ready, const uint8_t *buf,
                                     size_t len, lslam_ckpt_error_t *why)
{
    if (r == NULL || f == NULL || buf == NULL) {
        return LSLAM_ERR_ARG;
    }
    uint16_t n = 0;
    const lslam_status_t st = check_ckpt(L, buf, len, &n, why);
    if (st != LSLAM_OK) {
        return st;
    }
    if (n != 1u || !f_ready || !runq_ok(buf + LSLAM_CKPT_HEADER_BYTES)) {
        return refuse(why, LSLAM_CKPT_STATE);
    }
    memcpy(r, buf + LSLAM_CKPT_HEADER_BYTES, L->state);
    memcpy((uint8_t *)r + L->variant_at, &f, sizeof(f));
    if (why != NULL) {
        *why = LSLAM_CKPT_OK;
    }
    return LSLAM_OK;
}

lslam_status_t lslam_runner_checkpoint_restore(lslam_runner_t *r, lslam_filter_t *f, const uint8_t *buf, size_t len,
                                               lslam_ckpt_error_t *why)
{
    return restore_runner(&k_runner, r, f, f != NULL && f->initialised != 0u, buf, len, why);
}

lslam_status_t lslam3_runner_checkpoint_restore(lslam3_runner_t *r, lslam3_filter_t *f, const uint8_t *buf, size_t len,
                                                lslam_ckpt_error_t *why)
{
    return restore_runner(&k_runner3, r, f, f != NULL && f->initialised != 0u, buf, len, why);
}

const char *lslam_ckpt_error_str(lslam_ckpt_error_t e)
{
    switch (e) {
    case LSLAM_CKPT_OK: return "ok";
    case LSLAM_CKPT_TRUNCATED: return "cut short";
    case LSLAM_CKPT_MAGIC: return "not a checkpoint (no LSCK)";
    case LSLAM_CKPT_VERSION: return "another checkpoint format version";
    case LSLAM_CKPT_KIND: return "another dimension's or another kind of state (a filter's, a runner's)";
    case LSLAM_CKPT_BUILD: return "written by a build of other capacities or layout";
    case LSLAM_CKPT_SIZE: return "bytes after the checkpoint";
    case LSLAM_CKPT_CRC: return "the CRC does not match (the bytes were changed)";
    case LSLAM_CKPT_STATE: return "not a state the filter can run";
    }
    return "unknown";
}
