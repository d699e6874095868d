/* A map in bytes (include/lslam/mapio.h): the encoder, the checker and the reader, over the
 * filters' accessors; little-endian fields written byte by byte. */
#include "lslam/mapio.h"

#include <math.h>
#include <string.h>

#include "bytes.h"
#include "internal.h"
#include "internal3.h"

static const uint8_t k_magic[4] = {'L', 'S', 'M', 'P'};

uint32_t lslam_crc32(const uint8_t *p, size_t n)
{
    return lslam_crc_update(0xFFFFFFFFu, p, n) ^ 0xFFFFFFFFu;
}

/* a record's bytes in the format written (2: with the sighting count) or in format 1 (without) */
static size_t record_bytes_of(uint8_t dim, uint16_t format)
{
    const size_t hits = format >= 2u ? 2u : 0u;
    return dim == 2u ? LSLAM_MAP_RECORD2_BYTES - 2u + hits : dim == 3u ? LSLAM_MAP_RECORD3_BYTES - 2u + hits : 0u;
}

static size_t record_bytes(uint8_t dim)
{
    return record_bytes_of(dim, (uint16_t)LSLAM_MAP_FORMAT);
}

static uint16_t capacity_of(uint8_t dim)
{
    return (uint16_t)(dim == 2u ? LSLAM_MAX_LANDMARKS : LSLAM3_MAX_LANDMARKS);
}

size_t lslam_map_bytes(uint8_t dim, uint16_t n)
{
    const size_t r = record_bytes(dim);
    return r == 0u ? 0u : LSLAM_MAP_HEADER_BYTES + r * n;
}

static void put_record(uint8_t *r, uint8_t dim, const lslam_map_landmark_t *lm)
{
    const int nm = dim == 2u ? 2 : 3;
    const int np = dim == 2u ? 3 : 6;
    put_u32(r, lm->id);
    for (int c = 0; c < nm; c++) {
        put_f32(r + 4u + 4u * (size_t)c, lm->m[c]);
    }
    for (int q = 0; q < np; q++) {
        put_f32(r + 4u + 4u * (size_t)nm + 4u * (size_t)q, lm->P[q]);
    }
    if (dim == 2u) {
        r[24] = lm->confirmed != 0u ? 1u : 0u;
    }
    put_u16(r + (dim == 2u ? 25u : 40u), lm->hits);
}

/* the header of n records already in place, and the CRC over it all */
static void put_header(uint8_t *buf, uint8_t dim, uint16_t n)
{
    memcpy(buf, k_magic, 4);
    put_u16(buf + 4, (uint16_t)LSLAM_MAP_FORMAT);
    buf[6] = dim;
    buf[7] = 0u;
    put_u32(buf + 8, LSLAM_BUILD_KEY);
    put_u16(buf + 12, capacity_of(dim));
    put_u16(buf + 14, n);
    put_u32(buf + 16, (uint32_t)(record_bytes(dim) * n));
    put_u32(buf + 20, 0u);
    put_u32(buf + 20, lslam_crc32(buf, lslam_map_bytes(dim, n)));
}

/* the arguments of a write of n landmarks of dimension dim */
static lslam_status_t room(uint8_t dim, uint16_t n, const uint8_t *buf, size_t cap, const size_t *len)
{
    if (buf == NULL || len == NULL || record_bytes(dim) == 0u) {
        return LSLAM_ERR_ARG;
    }
    return n > capacity_of(dim) || cap < lslam_map_bytes(dim, n) ? LSLAM_ERR_CAPACITY : LSLAM_OK;
}

lslam_status_t lslam_map_encode(uint8_t dim, const lslam_map_landmark_t *lm, uint16_t n, uint8_t *buf, size_t cap,
                                size_t *len)
{
    if (lm == NULL && n > 0u) {
        return LSLAM_ERR_ARG;
    }
    const lslam_status_t st = room(dim, n, buf, cap, len);
    if (st != LSLAM_OK) {
        return st;
    }
    for (uint16_t i = 0; i < n; i++) {
        put_record(buf + LSLAM_MAP_HEADER_BYTES + record_bytes(dim) * i, dim, &lm[i]);
    }
    put_header(buf, dim, n);
    *len = lslam_map_bytes(dim, n);
    return LSLAM_OK;
}

/* landmark i of the filter's particle as a map record: 0, or -1 */
typedef int (*get_fn)(const void *f, uint16_t particle, uint16_t i, lslam_map_landmark_t *lm);

static int get_planar(const void *f, uint16_t particle, uint16_t i, lslam_map_landmark_t *lm)
{
    lslam_landmark_est_t e;
    if (lslam_landmark_get(f, particle, i, &e) != LSLAM_OK) {
        return -1;
    }
    lm->id = e.id;
    memcpy(lm->m, e.m, sizeof(e.m));
    memcpy(lm->P, e.P, sizeof(e.P));
    lm->confirmed = e.confirmed;
    lm->hits = ((const lslam_filter_t *)f)->particle[particle].lm[i].hits;
    return 0;
}

static int get_6dof(const void *f, uint16_t particle, uint16_t i, lslam_map_landmark_t *lm)
{
    lm->confirmed = 1u;
    if (lslam3_landmark_get(f, particle, i, lm->m, lm->P, &lm->id) != LSLAM_OK) {
        return -1;
    }
    lm->hits = ((const lslam3_filter_t *)f)->particle[particle].lm[i].hits;
    return 0;
}

/* n landmarks of a particle, each through get, into buf */
static lslam_status_t write_map(const void *f, get_fn get, uint8_t dim, uint16_t particle, uint16_t n, uint8_t *buf,
                                size_t cap, size_t *len)
{
    const lslam_status_t st = room(dim, n, buf, cap, len);
    if (st != LSLAM_OK) {
        return st;
    }
    for (uint16_t i = 0; i < n; i++) {
        lslam_map_landmark_t lm;
        memset(&lm, 0, sizeof(lm));
        if (get(f, particle, i, &lm) != 0) {
            return LSLAM_ERR_ARG;
        }
        put_record(buf + LSLAM_MAP_HEADER_BYTES + record_bytes(dim) * i, dim, &lm);
    }
    put_header(buf, dim, n);
    *len = lslam_map_bytes(dim, n);
    return LSLAM_OK;
}

lslam_status_t lslam_map_write(const lslam_filter_t *f, uint16_t particle, uint8_t *buf, size_t cap, size_t *len)
{
    if (f == NULL || f->initialised == 0u || particle >= f->pf.n) {
        return LSLAM_ERR_ARG;
    }
    return write_map(f, get_planar, 2u, particle, lslam_landmark_count(f, particle), buf, cap, len);
}

lslam_status_t lslam3_map_write(const lslam3_filter_t *f, uint16_t particle, uint8_t *buf, size_t cap, size_t *len)
{
    if (f == NULL || f->initialised == 0u || particle >= f->pf.n) {
        return LSLAM_ERR_ARG;
    }
    return write_map(f, get_6dof, 3u, particle, lslam3_landmark_count(f, particle), buf, cap, len);
}

static lslam_map_error_t check(const uint8_t *buf, size_t len, lslam_map_info_t *info)
{
    if (len < LSLAM_MAP_HEADER_BYTES) {
        return LSLAM_MAP_TRUNCATED;
    }
    if (memcmp(buf, k_magic, 4) != 0) {
        return LSLAM_MAP_MAGIC;
    }
    const uint16_t format = get_u16(buf + 4);
    if (format < 1u || format > LSLAM_MAP_FORMAT || buf[7] != 0u) {
        return LSLAM_MAP_VERSION;
    }
    const uint8_t dim = buf[6];
    const size_t rb = record_bytes_of(dim, format);
    if (rb == 0u) {
        return LSLAM_MAP_KIND;
    }
    const uint16_t n = get_u16(buf + 14);
    if (n > capacity_of(dim)) {
        return LSLAM_MAP_CAPACITY;
    }
    const size_t need = LSLAM_MAP_HEADER_BYTES + rb * n;
    if (get_u32(buf + 16) != rb * n) {
        return LSLAM_MAP_SIZE;
    }
    if (len < need) {
        return LSLAM_MAP_TRUNCATED;
    }
    if (len > need) {
        return LSLAM_MAP_SIZE;
    }
    /* the CRC over the header with its own field 0, then the records */
    uint8_t h[LSLAM_MAP_HEADER_BYTES];
    memcpy(h, buf, sizeof(h));
    put_u32(h + 20, 0u);
    const uint32_t c = lslam_crc_update(lslam_crc_update(0xFFFFFFFFu, h, sizeof(h)), buf + LSLAM_MAP_HEADER_BYTES,
                                  need - LSLAM_MAP_HEADER_BYTES);
    if ((c ^ 0xFFFFFFFFu) != get_u32(buf + 20)) {
        return LSLAM_MAP_CRC;
    }
    const int nm = dim == 2u ? 2 : 3;
    const int np = dim == 2u ? 3 : 6;
    for (uint16_t i = 0; i < n; i++) {
        const uint8_t *r = buf + LSLAM_MAP_HEADER_BYTES + rb * i;
        for (int q = 0; q < nm + np; q++) {
            if (!isfinite(get_f32(r + 4u + 4u * (size_t)q))) {
                return LSLAM_MAP_VALUE;
            }
        }
        const float v0 = get_f32(r + 4u + 4u * (size_t)nm);
        const float v1 = get_f32(r + 4u + 4u * (size_t)nm + (dim == 2u ? 8u : 12u)); /* yy */
        const float v2 = dim == 3u ? get_f32(r + 4u + 4u * (size_t)nm + 20u) : 0.0f;
        if (v0 < 0.0f || v1 < 0.0f || v2 < 0.0f || (dim == 2u && r[24] > 1u)) {
            return LSLAM_MAP_VALUE;
        }
    }
    if (info != NULL) {
        info->dim = dim;
        info->count = n;
        info->capacity = get_u16(buf + 12);
        info->build_key = get_u32(buf + 8);
    }
    return LSLAM_MAP_OK;
}

lslam_status_t lslam_map_check(const uint8_t *buf, size_t len, lslam_map_info_t *info, lslam_map_error_t *why)
{
    if (buf == NULL) {
        return LSLAM_ERR_ARG;
    }
    const lslam_map_error_t e = check(buf, len, info);
    if (why != NULL) {
        *why = e;
    }
    return e == LSLAM_MAP_OK ? LSLAM_OK : LSLAM_ERR_NUMERIC;
}

lslam_status_t lslam_map_landmark(const uint8_t *buf, size_t len, uint16_t i, lslam_map_landmark_t *out)
{
    if (buf == NULL || out == NULL || len < LSLAM_MAP_HEADER_BYTES) {
        return LSLAM_ERR_ARG;
    }
    const uint8_t dim = buf[6];
    const uint16_t format = get_u16(buf + 4);
    const size_t rb = format >= 1u && format <= LSLAM_MAP_FORMAT ? record_bytes_of(dim, format) : 0u;
    if (rb == 0u || i >= get_u16(buf + 14) || len < LSLAM_MAP_HEADER_BYTES + rb * ((size_t)i + 1u)) {
        return LSLAM_ERR_ARG;
    }
    const uint8_t *r = buf + LSLAM_MAP_HEADER_BYTES + rb * i;
    memset(out, 0, sizeof(*out));
    const int nm = dim == 2u ? 2 : 3;
    const int np = dim == 2u ? 3 : 6;
    out->id = get_u32(r);
    for (int c = 0; c < nm; c++) {
        out->m[c] = get_f32(r + 4u + 4u * (size_t)c);
    }
    for (int q = 0; q < np; q++) {
        out->P[q] = get_f32(r + 4u + 4u * (size_t)nm + 4u * (size_t)q);
    }
    out->confirmed = dim == 2u ? r[24] : 1u;
    out->hits = format >= 2u ? get_u16(r + (dim == 2u ? 25u : 40u)) : 1u; /* format 1: seen, how often unknown */
    return LSLAM_OK;
}

lslam_status_t lslam_map_load(lslam_filter_t *f, const uint8_t *buf, size_t len, lslam_map_error_t *why)
{
    if (f == NULL || buf == NULL) {
        return LSLAM_ERR_ARG;
    }
    if (f->initialised == 0u) {
        return LSLAM_ERR_STATE;
    }
    if (f->prm.kind == LSLAM_FILTER_LSLAM_PAPER) {
        return LSLAM_ERR_ARG; /* its landmarks are filters of their own with the robot: no map to start from */
    }
    for (uint16_t i = 0; i < f->prm.n_particles; i++) {
        if (f->particle[i].n_lm != 0u || f->scan != 0u) {
            return LSLAM_ERR_STATE; /* a map is where a run starts */
        }
    }
    lslam_map_info_t info;
    lslam_map_error_t e = check(buf, len, &info);
    if (e == LSLAM_MAP_OK && info.dim != 2u) {
        e = LSLAM_MAP_KIND;
    }
    if (why != NULL) {
        *why = e;
    }
    if (e != LSLAM_MAP_OK) {
        return LSLAM_ERR_NUMERIC;
    }
    /* tentative landmarks stay tentative where the filter keeps such (promote_hits > 1) */
    const int keep_tentative = f->prm.promote_hits > 1u;
    uint16_t tentative = 0;
    uint32_t max_id = 0;
    for (uint16_t k = 0; k < info.count; k++) {
        lslam_map_landmark_t lm;
        memset(&lm, 0, sizeof(lm));
        (void)lslam_map_landmark(buf, len, k, &lm);
        tentative = (uint16_t)(tentative + (keep_tentative && lm.confirmed == 0u));
        max_id = lm.id > max_id && lm.id != LSLAM_ID_UNKNOWN ? lm.id : max_id;
    }
    if (tentative > LSLAM_MAX_TENTATIVE) {
        return LSLAM_ERR_CAPACITY;
    }
    for (uint16_t i = 0; i < f->prm.n_particles; i++) {
        for (uint16_t k = 0; k < info.count; k++) {
            lslam_map_landmark_t lm;
            memset(&lm, 0, sizeof(lm));
            (void)lslam_map_landmark(buf, len, k, &lm);
            /* a frozen record independent of the robot (Pdep 0): what the dense filters take in
             * exactly when it is seen; FastSLAM's landmark filter as it is */
            const uint16_t l = lslam_lm_put(f, &f->particle[i], lm.m, lm.P, lm.id, keep_tentative && lm.confirmed == 0u);
            LSLAM_ASSERT(l != LSLAM_NONE);
            f->particle[i].lm[l].hits = (uint8_t)(lm.hits < 255u ? lm.hits : 255u); /* the record's saturates */
        }
    }
    if (f->prm.known_association == 0u && max_id >= f->next_id && max_id < LSLAM_ID_UNKNOWN - 1u) {
        f->next_id = max_id + 1u; /* the filter's new landmarks after the map's */
    }
    return LSLAM_OK;
}

lslam_status_t lslam3_map_load(lslam3_filter_t *f, const uint8_t *buf, size_t len, lslam_map_error_t *why)
{
    if (f == NULL || buf == NULL) {
        return LSLAM_ERR_ARG;
    }
    if (f->initialised == 0u) {
        return LSLAM_ERR_STATE;
    }
    for (uint16_t i = 0; i < f->prm.n_particles; i++) {
        if (f->particle[i].n_lm != 0u || f->scan != 0u) {
            return LSLAM_ERR_STATE;
        }
    }
    lslam_map_info_t info;
    lslam_map_error_t e = check(buf, len, &info);
    if (e == LSLAM_MAP_OK && info.dim != 3u) {
        e = LSLAM_MAP_KIND;
    }
    if (why != NULL) {
        *why = e;
    }
    if (e != LSLAM_MAP_OK) {
        return LSLAM_ERR_NUMERIC;
    }
    uint32_t max_id = 0;
    for (uint16_t i = 0; i < f->prm.n_particles; i++) {
        lslam3_particle_t *pt = &f->particle[i];
        for (uint16_t k = 0; k < info.count; k++) {
            lslam_map_landmark_t lm;
            memset(&lm, 0, sizeof(lm));
            (void)lslam_map_landmark(buf, len, k, &lm);
            /* a record out of the dense filter, independent of the robot (Pdep 0): the dense
             * filters take it in exactly when it is seen; FastSLAM's landmark filter is it */
            lslam3_landmark_t *r = &pt->lm[k];
            *r = (lslam3_landmark_t){.slot = LSLAM_NONE};
            memcpy(r->m, lm.m, sizeof(r->m));
            memcpy(r->P, lm.P, sizeof(r->P));
            r->id = lm.id;
            r->hits = (uint8_t)(lm.hits < 255u ? lm.hits : 255u); /* the record's saturates */
            r->last_seen = f->scan;
            max_id = lm.id > max_id && lm.id != LSLAM_ID_UNKNOWN ? lm.id : max_id;
        }
        pt->n_lm = info.count;
    }
    if (f->prm.known_association == 0u && max_id >= f->next_id && max_id < LSLAM_ID_UNKNOWN - 1u) {
        f->next_id = max_id + 1u;
    }
    return LSLAM_OK;
}

const char *lslam_map_error_str(lslam_map_error_t e)
{
    switch (e) {
    case LSLAM_MAP_OK: return "ok";
    case LSLAM_MAP_TRUNCATED: return "cut short: fewer bytes than its header says";
    case LSLAM_MAP_MAGIC: return "not an lslam map (no LSMP)";
    case LSLAM_MAP_VERSION: return "another format version";
    case LSLAM_MAP_KIND: return "another dimension than the filter's (2: planar, 3: 6-DoF)";
    case LSLAM_MAP_CAPACITY: return "more landmarks than this build holds";
    case LSLAM_MAP_SIZE: return "its size is not its header's";
    case LSLAM_MAP_CRC: return "the CRC does not match: the bytes were changed";
    case LSLAM_MAP_VALUE: return "a value not finite or a negative variance";
    default: return "unknown";
    }
}
