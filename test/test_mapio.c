/* A map in bytes (src/mapio.c): a planar and a 6-DoF filter's map written, checked and read
 * back equal to the filter's landmarks; decoded and encoded again, the same bytes; every single
 * bit flipped, every cut, a byte after it, another version, dimension or capacity refused with
 * its cause; a buffer too small refused with nothing written; the CRC is the standard one. */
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
#include "lslam/mapio.h"

enum { STEPS2 = 160 };

static uint8_t g_buf[LSLAM_MAP_HEADER_BYTES + LSLAM_MAP_RECORD3_BYTES * 512];
static uint8_t g_again[sizeof(g_buf)];

/* the standard check value of CRC-32/IEEE: "123456789" -> 0xCBF43926 */
static void the_crc_is_the_standard_one(void **state)
{
    (void)state;
    assert_int_equal(lslam_crc32((const uint8_t *)"123456789", 9), 0xCBF43926u);
    assert_int_equal(lslam_crc32(NULL, 0), 0u);
}

/* decoded landmark by landmark and encoded again: the same bytes */
static void reencode(const uint8_t *buf, size_t len)
{
    lslam_map_info_t info;
    lslam_map_error_t why;
    assert_int_equal(lslam_map_check(buf, len, &info, &why), LSLAM_OK);
    static lslam_map_landmark_t lm[512];
    for (uint16_t i = 0; i < info.count; i++) assert_int_equal(lslam_map_landmark(buf, len, i, &lm[i]), LSLAM_OK);
    assert_int_equal(lslam_map_landmark(buf, len, info.count, &lm[0]), LSLAM_ERR_ARG);
    size_t len2 = 0;
    assert_int_equal(lslam_map_encode(info.dim, lm, info.count, g_again, sizeof(g_again), &len2), LSLAM_OK);
    assert_int_equal(len2, len);
    assert_memory_equal(g_again, buf, len);
}

/* every single bit of the map flipped: refused (the CRC, or a header rule before it) */
static void every_flip_is_refused(uint8_t *buf, size_t len)
{
    for (size_t i = 0; i < len; i++) {
        for (int b = 0; b < 8; b++) {
            buf[i] ^= (uint8_t)(1u << b);
            lslam_map_error_t why = LSLAM_MAP_OK;
            assert_int_equal(lslam_map_check(buf, len, NULL, &why), LSLAM_ERR_NUMERIC);
            assert_int_not_equal(why, LSLAM_MAP_OK);
            buf[i] ^= (uint8_t)(1u << b);
        }
    }
    for (size_t cut = 0; cut < len; cut++) {
        lslam_map_error_t why = LSLAM_MAP_OK;
        assert_int_equal(lslam_map_check(buf, cut, NULL, &why), LSLAM_ERR_NUMERIC);
        assert_int_equal(why, LSLAM_MAP_TRUNCATED);
    }
    lslam_map_error_t why = LSLAM_MAP_OK;
    assert_int_equal(lslam_map_check(buf, len + 1u, NULL, &why), LSLAM_ERR_NUMERIC);
    assert_int_equal(why, LSLAM_MAP_SIZE);
    assert_int_equal(lslam_map_check(buf, len, NULL, &why), LSLAM_OK);
}

/* 40 steps straight along a row of posts (3 m apart, 4 m either side), the ones within 10 m seen
 * each scan, under unknown association; pose: the truth, moved along */
static void posts_drive(lslam_filter_t *f, double pose[3])
{
    for (int k = 0; k < 40; k++) {
        assert_int_equal(lslam_control(f, (int64_t)k * 100000, 2.0f, 0.0f), LSLAM_OK);
        lslam_obs_t o[8];
        uint16_t n = 0;
        for (int j = 0; j < 16 && n < 8; j++) {
            const double lx = 3.0 * j, ly = j % 2 ? 4.0 : -4.0;
            if (hypot(lx - pose[0], ly) < 10.0) o[n++] = obs_of(pose, lx, ly, LSLAM_ID_UNKNOWN);
        }
        assert_int_equal(lslam_observe(f, (int64_t)k * 100000, o, n, NULL), LSLAM_OK);
        pose[0] += 0.2;
    }
}

static void a_planar_map_round_trips(void **state)
{
    (void)state;
    lslam_filter_t *f = new_filter();
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 4);
    p.promote_hits = 3; /* tentative ones too */
    const lslam_pose_t s0 = {0, 0, 0};
    assert_int_equal(lslam_init(f, &p, &s0, 3), LSLAM_OK);
    double pose[3] = {0, 0, 0};
    posts_drive(f, pose);
    /* one sighting of a new post: a tentative landmark */
    assert_int_equal(lslam_control(f, 4000000, 2.0f, 0.0f), LSLAM_OK);
    const lslam_obs_t once = obs_of(pose, pose[0] + 5.0, 0.5, LSLAM_ID_UNKNOWN);
    assert_int_equal(lslam_observe(f, 4000000, &once, 1, NULL), LSLAM_OK);
    const uint16_t best = lslam_best_particle(f);
    const uint16_t n = lslam_landmark_count(f, best);
    assert_true(n > 5);
    size_t len = 0;
    assert_int_equal(lslam_map_write(f, best, g_buf, lslam_map_bytes(2, n) - 1u, &len), LSLAM_ERR_CAPACITY);
    assert_int_equal(lslam_map_write(f, best, g_buf, sizeof(g_buf), &len), LSLAM_OK);
    assert_int_equal(len, lslam_map_bytes(2, n));
    assert_int_equal(len, LSLAM_MAP_HEADER_BYTES + LSLAM_MAP_RECORD2_BYTES * n);
    lslam_map_info_t info;
    assert_int_equal(lslam_map_check(g_buf, len, &info, NULL), LSLAM_OK);
    assert_int_equal(info.dim, 2);
    assert_int_equal(info.count, n);
    assert_int_equal(info.capacity, LSLAM_MAX_LANDMARKS);
    assert_int_equal(info.build_key, LSLAM_BUILD_KEY);
    int tentative = 0;
    for (uint16_t i = 0; i < n; i++) {
        lslam_landmark_est_t e;
        lslam_map_landmark_t m;
        assert_int_equal(lslam_landmark_get(f, best, i, &e), LSLAM_OK);
        assert_int_equal(lslam_map_landmark(g_buf, len, i, &m), LSLAM_OK);
        assert_int_equal(m.id, e.id);
        assert_memory_equal(m.m, e.m, sizeof(e.m));
        assert_memory_equal(m.P, e.P, sizeof(e.P));
        assert_int_equal(m.confirmed, e.confirmed);
        tentative += e.confirmed == 0u;
    }
    print_message("  planar: %u landmarks (%d tentative), %zu bytes\n", n, tentative, len);
    assert_true(tentative > 0);
    reencode(g_buf, len);
    every_flip_is_refused(g_buf, len);
    free(f);
}

/* a map in format 1 (no sightings): records of 25 / 40 bytes, the header's version 1 and CRC */
static size_t as_format1(const uint8_t *v2, size_t len, uint8_t *out)
{
    const uint8_t dim = v2[6];
    const size_t r2 = dim == 2u ? LSLAM_MAP_RECORD2_BYTES : LSLAM_MAP_RECORD3_BYTES, r1 = r2 - 2u;
    const size_t n = (len - LSLAM_MAP_HEADER_BYTES) / r2;
    memcpy(out, v2, LSLAM_MAP_HEADER_BYTES);
    out[4] = 1u;
    for (size_t i = 0; i < n; i++) memcpy(out + LSLAM_MAP_HEADER_BYTES + r1 * i, v2 + LSLAM_MAP_HEADER_BYTES + r2 * i, r1);
    const uint32_t rb = (uint32_t)(r1 * n);
    for (int b = 0; b < 4; b++) out[16 + b] = (uint8_t)(rb >> (8 * b));
    memset(out + 20, 0, 4);
    const size_t l1 = LSLAM_MAP_HEADER_BYTES + r1 * n;
    const uint32_t c = lslam_crc32(out, l1);
    for (int b = 0; b < 4; b++) out[20 + b] = (uint8_t)(c >> (8 * b));
    return l1;
}

/* the sightings of a map's count landmarks: their sum and the most of one (each at least 1) */
static void sightings_of(const uint8_t *buf, size_t len, uint16_t count, uint32_t *sum, uint32_t *most)
{
    *sum = *most = 0;
    for (uint16_t i = 0; i < count; i++) {
        lslam_map_landmark_t m;
        assert_int_equal(lslam_map_landmark(buf, len, i, &m), LSLAM_OK);
        assert_true(m.hits >= 1u);
        *sum += m.hits;
        *most = m.hits > *most ? m.hits : *most;
    }
}

/* a landmark's sightings (both dimensions): every match of it and its start, so over one
 * particle's map they add up to the filter's matched and new counters; written in the map, loaded
 * back, read from format 1 (as 1 each) */
static void a_map_keeps_the_sightings(void **state)
{
    (void)state;
    lslam_filter_t *f = new_filter();
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 1);
    const lslam_pose_t s0 = {0, 0, 0};
    assert_int_equal(lslam_init(f, &p, &s0, 3), LSLAM_OK);
    double pose[3] = {0, 0, 0};
    posts_drive(f, pose);
    const lslam_counters_t *c = lslam_counters(f);
    assert_int_equal(c->deleted, 0);
    size_t len = 0;
    assert_int_equal(lslam_map_write(f, 0, g_buf, sizeof(g_buf), &len), LSLAM_OK);
    lslam_map_info_t info;
    assert_int_equal(lslam_map_check(g_buf, len, &info, NULL), LSLAM_OK);
    uint32_t sum = 0, most = 0;
    sightings_of(g_buf, len, info.count, &sum, &most);
    print_message("  planar: %u landmarks, %u sightings (at most %u), matched %u + new %u\n", info.count, sum, most,
                  c->matched, c->new_landmarks);
    assert_int_equal(sum, c->matched + c->new_landmarks);
    assert_true(most > 5u);
    /* loaded and written again: the same sightings (the same bytes) */
    lslam_filter_t *g = new_filter();
    assert_int_equal(lslam_init(g, &p, &s0, 4), LSLAM_OK);
    assert_int_equal(lslam_map_load(g, g_buf, len, NULL), LSLAM_OK);
    size_t l2 = 0;
    assert_int_equal(lslam_map_write(g, 0, g_again, sizeof(g_again), &l2), LSLAM_OK);
    assert_int_equal(l2, len);
    assert_memory_equal(g_again, g_buf, len);
    /* format 1: read, every landmark as before with one sighting */
    static uint8_t v1[sizeof(g_buf)];
    const size_t l1 = as_format1(g_buf, len, v1);
    lslam_map_info_t i1;
    assert_int_equal(lslam_map_check(v1, l1, &i1, NULL), LSLAM_OK);
    assert_int_equal(i1.count, info.count);
    for (uint16_t i = 0; i < info.count; i++) {
        lslam_map_landmark_t a, b;
        assert_int_equal(lslam_map_landmark(g_buf, len, i, &a), LSLAM_OK);
        assert_int_equal(lslam_map_landmark(v1, l1, i, &b), LSLAM_OK);
        assert_int_equal(b.hits, 1u);
        b.hits = a.hits;
        assert_memory_equal(&a, &b, sizeof(a));
    }
    v1[4] = 3u; /* a later format: refused */
    lslam_map_error_t why = LSLAM_MAP_OK;
    assert_int_equal(lslam_map_check(v1, l1, NULL, &why), LSLAM_ERR_NUMERIC);
    assert_int_equal(why, LSLAM_MAP_VERSION);
    /* 6-DoF: one particle over the ring */
    lslam3_filter_t *f3 = new_filter3(), *g3 = new_filter3();
    lslam3_params_t prm;
    ring_params(&prm, LSLAM_FILTER_LSLAM);
    prm.n_particles = 1;
    prm.known_association = 0;
    assert_int_equal(lslam3_init(f3, &prm, k_p0, k_R0, 4), LSLAM_OK);
    ring_drive(f3, 60, 0, NULL, NULL);
    const lslam3_counters_t *c3 = lslam3_counters(f3);
    assert_int_equal(lslam3_map_write(f3, 0, g_buf, sizeof(g_buf), &len), LSLAM_OK);
    assert_int_equal(lslam_map_check(g_buf, len, &info, NULL), LSLAM_OK);
    sightings_of(g_buf, len, info.count, &sum, &most);
    print_message("  6-DoF: %u landmarks, %u sightings (at most %u), matched %u + new %u\n", info.count, sum, most,
                  c3->matched, c3->new_landmarks);
    assert_int_equal(sum, c3->matched + c3->new_landmarks);
    assert_true(most > 5u);
    assert_int_equal(lslam3_init(g3, &prm, k_p0, k_R0, 5), LSLAM_OK);
    assert_int_equal(lslam3_map_load(g3, g_buf, len, NULL), LSLAM_OK);
    assert_int_equal(lslam3_map_write(g3, 0, g_again, sizeof(g_again), &l2), LSLAM_OK);
    assert_int_equal(l2, len);
    assert_memory_equal(g_again, g_buf, len);
    const size_t l13 = as_format1(g_buf, len, v1);
    assert_int_equal(lslam_map_check(v1, l13, &i1, NULL), LSLAM_OK);
    assert_int_equal(lslam3_init(g3, &prm, k_p0, k_R0, 5), LSLAM_OK);
    assert_int_equal(lslam3_map_load(g3, v1, l13, NULL), LSLAM_OK);
    assert_int_equal(lslam3_landmark_count(g3, 0), info.count);
    /* a map's count beyond the 6-DoF record's byte (another build's, or a long drive's) saturates
     * at 255 when loaded: 256 and 300 are not 0 and 44 */
    {
        static lslam_map_landmark_t lm3[512];
        assert_true(info.count >= 3u && info.count <= 512u);
        for (uint16_t i = 0; i < info.count; i++) assert_int_equal(lslam_map_landmark(g_buf, len, i, &lm3[i]), LSLAM_OK);
        lm3[0].hits = 256u;
        lm3[1].hits = 300u;
        lm3[2].hits = 254u;
        size_t l3 = 0;
        assert_int_equal(lslam_map_encode(3u, lm3, info.count, v1, sizeof(v1), &l3), LSLAM_OK);
        assert_int_equal(lslam3_init(g3, &prm, k_p0, k_R0, 5), LSLAM_OK);
        assert_int_equal(lslam3_map_load(g3, v1, l3, NULL), LSLAM_OK);
        const uint16_t want[3] = {255u, 255u, 254u};
        for (uint16_t i = 0; i < 3; i++) {
            int found = 0;
            for (uint16_t l = 0; l < g3->particle[0].n_lm; l++) {
                if (g3->particle[0].lm[l].id == lm3[i].id) {
                    assert_int_equal(g3->particle[0].lm[l].hits, want[i]);
                    found = 1;
                }
            }
            assert_true(found);
        }
    }
    free(f);
    free(g);
    free(f3);
    free(g3);
}

static void a_6dof_map_round_trips(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    ring_params(&prm, LSLAM_FILTER_LSLAM);
    prm.known_association = 0;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 5), LSLAM_OK);
    ring_drive(f, 60, 0, NULL, NULL);
    const uint16_t n = lslam3_landmark_count(f, 0);
    assert_true(n > 5);
    size_t len = 0;
    assert_int_equal(lslam3_map_write(f, 0, g_buf, sizeof(g_buf), &len), LSLAM_OK);
    assert_int_equal(len, LSLAM_MAP_HEADER_BYTES + LSLAM_MAP_RECORD3_BYTES * n);
    lslam_map_info_t info;
    assert_int_equal(lslam_map_check(g_buf, len, &info, NULL), LSLAM_OK);
    assert_int_equal(info.dim, 3);
    assert_int_equal(info.count, n);
    assert_int_equal(info.capacity, LSLAM3_MAX_LANDMARKS);
    for (uint16_t i = 0; i < n; i++) {
        float m[3], P[6];
        uint32_t id;
        lslam_map_landmark_t r;
        assert_int_equal(lslam3_landmark_get(f, 0, i, m, P, &id), LSLAM_OK);
        assert_int_equal(lslam_map_landmark(g_buf, len, i, &r), LSLAM_OK);
        assert_int_equal(r.id, id);
        assert_memory_equal(r.m, m, sizeof(m));
        assert_memory_equal(r.P, P, sizeof(P));
    }
    print_message("  6-DoF: %u landmarks, %zu bytes (%u per landmark)\n", n, len, LSLAM_MAP_RECORD3_BYTES);
    reencode(g_buf, len);
    every_flip_is_refused(g_buf, len);
    free(f);
}

/* maps of another version, dimension, capacity or values: the cause named (their CRCs right) */
static void foreign_maps_are_refused_with_their_cause(void **state)
{
    (void)state;
    lslam_map_landmark_t lm[2];
    memset(lm, 0, sizeof(lm));
    lm[0].id = 7;
    lm[0].m[0] = 1.0f;
    lm[0].P[0] = lm[0].P[2] = 0.1f;
    lm[1] = lm[0];
    lm[1].id = 8;
    size_t len = 0;
    assert_int_equal(lslam_map_encode(2, lm, 2, g_buf, sizeof(g_buf), &len), LSLAM_OK);
    assert_int_equal(lslam_map_encode(4, lm, 2, g_buf, sizeof(g_buf), &len), LSLAM_ERR_ARG);
    assert_int_equal(lslam_map_encode(2, lm, (uint16_t)(LSLAM_MAX_LANDMARKS + 1), g_buf, sizeof(g_buf), &len),
                     LSLAM_ERR_CAPACITY);
    memset(g_again, 0xA5, sizeof(g_again));
    assert_int_equal(lslam_map_encode(2, lm, 2, g_again, len - 1u, &len), LSLAM_ERR_CAPACITY);
    for (size_t i = 0; i < 64; i++) assert_int_equal(g_again[i], 0xA5); /* nothing written */
    assert_int_equal(lslam_map_encode(2, lm, 2, g_buf, sizeof(g_buf), &len), LSLAM_OK);
    struct {
        size_t at;
        uint8_t v;
        lslam_map_error_t want;
    } cases[] = {{0, 'X', LSLAM_MAP_MAGIC}, {4, 3, LSLAM_MAP_VERSION}, {4, 0, LSLAM_MAP_VERSION},
                 {4, 1, LSLAM_MAP_SIZE} /* format 1's records are shorter */, {6, 4, LSLAM_MAP_KIND},
                 {6, 3, LSLAM_MAP_SIZE} /* a 6-DoF header over planar records */};
    for (size_t c = 0; c < sizeof(cases) / sizeof(cases[0]); c++) {
        memcpy(g_again, g_buf, len);
        g_again[cases[c].at] = cases[c].v;
        /* the CRC made right again, so that the rule itself is what refuses */
        g_again[20] = g_again[21] = g_again[22] = g_again[23] = 0;
        const uint32_t crc = lslam_crc32(g_again, len);
        for (int b = 0; b < 4; b++) g_again[20 + b] = (uint8_t)(crc >> (8 * b));
        lslam_map_error_t why = LSLAM_MAP_OK;
        assert_int_equal(lslam_map_check(g_again, len, NULL, &why), LSLAM_ERR_NUMERIC);
        assert_int_equal(why, cases[c].want);
        assert_non_null(lslam_map_error_str(why));
    }
    /* more landmarks than this build holds: the count beyond the capacity */
    memcpy(g_again, g_buf, len);
    g_again[14] = (uint8_t)((LSLAM_MAX_LANDMARKS + 1) & 0xFF);
    g_again[15] = (uint8_t)((LSLAM_MAX_LANDMARKS + 1) >> 8);
    lslam_map_error_t why = LSLAM_MAP_OK;
    assert_int_equal(lslam_map_check(g_again, len, NULL, &why), LSLAM_ERR_NUMERIC);
    assert_int_equal(why, LSLAM_MAP_CAPACITY);
    /* a negative variance and a NaN, written with a right CRC */
    lm[1].P[2] = -0.1f;
    assert_int_equal(lslam_map_encode(2, lm, 2, g_again, sizeof(g_again), &len), LSLAM_OK);
    assert_int_equal(lslam_map_check(g_again, len, NULL, &why), LSLAM_ERR_NUMERIC);
    assert_int_equal(why, LSLAM_MAP_VALUE);
    lm[1].P[2] = 0.1f;
    lm[0].m[1] = NAN;
    assert_int_equal(lslam_map_encode(2, lm, 2, g_again, sizeof(g_again), &len), LSLAM_OK);
    assert_int_equal(lslam_map_check(g_again, len, NULL, &why), LSLAM_ERR_NUMERIC);
    assert_int_equal(why, LSLAM_MAP_VALUE);
    assert_int_equal(lslam_map_check(NULL, 0, NULL, &why), LSLAM_ERR_ARG);
    /* an empty map is a map */
    assert_int_equal(lslam_map_encode(3, NULL, 0, g_again, sizeof(g_again), &len), LSLAM_OK);
    assert_int_equal(len, LSLAM_MAP_HEADER_BYTES);
    assert_int_equal(lslam_map_check(g_again, len, NULL, &why), LSLAM_OK);
}

/* the ring's map: its landmarks (those of `keep`) with a 0.1 m sd, ids 0 .. 15 */
static size_t ring_map(uint32_t keep, uint8_t *buf)
{
    lslam_map_landmark_t lm[16];
    uint16_t n = 0;
    for (int j = 0; j < 16; j++) {
        if (!(keep & (1u << j))) continue;
        double m[2];
        planar_ring_landmark(j, m);
        memset(&lm[n], 0, sizeof(lm[n]));
        lm[n].id = (uint32_t)j;
        lm[n].m[0] = (float)m[0];
        lm[n].m[1] = (float)m[1];
        lm[n].P[0] = lm[n].P[2] = 0.01f;
        lm[n].confirmed = 1u;
        n++;
    }
    size_t len = 0;
    assert_int_equal(lslam_map_encode(2, lm, n, buf, sizeof(g_buf), &len), LSLAM_OK);
    return len;
}

static void ring_params2(lslam_params_t *p, lslam_filter_kind_t k)
{
    bicycle_params(p, k, 8);
    p->fov_rad = 3.1415927f;
    p->max_range_m = 12.0f;
}

/* a filter started on a map: its landmarks in every particle as the map has them (written back,
 * the map's bytes); localising on it (no new landmarks) every kind stays near the truth through
 * the drive and counts what the map lacks (unmapped); mapping on from a part of it, the filter
 * adds the rest with ids after the map's */
static void a_filter_starts_on_a_map(void **state)
{
    (void)state;
    lslam_filter_t *f = new_filter();
    const lslam_pose_t start = {0.0f, 0.0f, 0.0f};
    const lslam_filter_kind_t kinds[4] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_EXACT, LSLAM_FILTER_FASTSLAM1,
                                          LSLAM_FILTER_FASTSLAM2};
    for (int v = 0; v < 4; v++) {
        for (int part = 0; part <= 1; part++) {
            const uint32_t keep = part ? 0x7777u : 0xffffu; /* 12 of 16, or all */
            const uint16_t nmap = part ? 12 : 16;
            const size_t len = ring_map(keep, g_buf);
            for (int localise = 1; localise >= 0; localise--) {
                lslam_params_t p;
                ring_params2(&p, kinds[v]);
                p.localise = (uint8_t)localise;
                p.active_slots = 6;
                assert_int_equal(lslam_init(f, &p, &start, 5), LSLAM_OK);
                lslam_map_error_t why = LSLAM_MAP_CRC;
                assert_int_equal(lslam_map_load(f, g_buf, len, &why), LSLAM_OK);
                assert_int_equal(why, LSLAM_MAP_OK);
                for (uint16_t i = 0; i < p.n_particles; i++) assert_int_equal(lslam_landmark_count(f, i), nmap);
                size_t l2 = 0;
                assert_int_equal(lslam_map_write(f, 3, g_again, sizeof(g_again), &l2), LSLAM_OK);
                assert_int_equal(l2, len);
                assert_memory_equal(g_again, g_buf, len); /* load, write: the same bytes */
                static float est[STEPS2][3];
                planar_ring_drive(f, 0, STEPS2, est);
                double worst = 0.0;
                for (int k = 0; k < STEPS2; k += 2) {
                    double t[3];
                    planar_ring_truth(k, t);
                    const double e = hypot(est[k][0] - t[0], est[k][1] - t[1]);
                    worst = e > worst ? e : worst;
                }
                const lslam_counters_t *c = lslam_counters(f);
                const uint16_t best = lslam_best_particle(f);
                if (localise) {
                    assert_int_equal(c->new_landmarks, 0);
                    assert_int_equal(lslam_landmark_count(f, best), nmap);
                    assert_true(part ? c->unmapped > 0u : c->unmapped == 0u);
                    assert_true(worst < 0.5);
                } else {
                    assert_int_equal(c->unmapped, 0);
                    assert_true(part ? lslam_landmark_count(f, best) > nmap : c->new_landmarks == 0u);
                    for (uint16_t l = nmap; l < lslam_landmark_count(f, best); l++) {
                        lslam_landmark_est_t e;
                        assert_int_equal(lslam_landmark_get(f, best, l, &e), LSLAM_OK);
                        const uint32_t map_max = part ? 14u : 15u; /* 0x7777: ids up to 14 */
                        if (!(e.id > map_max)) fail_msg("landmark %u: id %u, not after the map's", l, e.id);
                    }
                }
                if (part == 1)
                    print_message("  %s on 12 of 16 landmarks, %s: worst error %.3f m, %u landmarks, %u unmapped\n",
                                  lslam_filter_name(kinds[v]), localise ? "localising" : "mapping on", worst,
                                  lslam_landmark_count(f, best), c->unmapped);
            }
        }
    }
    free(f);
}

/* a map the filter cannot start from is refused with its cause, the filter unchanged */
static void a_refused_map_leaves_the_filter_as_it_was(void **state)
{
    (void)state;
    lslam_filter_t *f = new_filter(), *snap = new_filter();
    const lslam_pose_t start = {0.0f, 0.0f, 0.0f};
    lslam_params_t p;
    ring_params2(&p, LSLAM_FILTER_LSLAM);
    assert_int_equal(lslam_init(f, &p, &start, 5), LSLAM_OK);
    const size_t len = ring_map(0xffffu, g_buf);
    memcpy(snap, f, sizeof(*f));
    lslam_map_error_t why = LSLAM_MAP_OK;
    memcpy(g_again, g_buf, len);
    g_again[30] ^= 4u;
    assert_int_equal(lslam_map_load(f, g_again, len, &why), LSLAM_ERR_NUMERIC);
    assert_int_equal(why, LSLAM_MAP_CRC);
    assert_int_equal(lslam_map_load(f, g_buf, len - 1u, &why), LSLAM_ERR_NUMERIC);
    assert_int_equal(why, LSLAM_MAP_TRUNCATED);
    assert_memory_equal(f, snap, sizeof(*f));
    /* a 6-DoF map */
    lslam_map_landmark_t lm3;
    memset(&lm3, 0, sizeof(lm3));
    lm3.P[0] = lm3.P[3] = lm3.P[5] = 1.0f;
    size_t l3 = 0;
    assert_int_equal(lslam_map_encode(3, &lm3, 1, g_again, sizeof(g_again), &l3), LSLAM_OK);
    assert_int_equal(lslam_map_load(f, g_again, l3, &why), LSLAM_ERR_NUMERIC);
    assert_int_equal(why, LSLAM_MAP_KIND);
    assert_memory_equal(f, snap, sizeof(*f));
    assert_int_equal(lslam_map_load(NULL, g_buf, len, &why), LSLAM_ERR_ARG);
    assert_int_equal(lslam_map_load(f, NULL, len, &why), LSLAM_ERR_ARG);
    /* after a scan: a map is where a run starts */
    planar_ring_drive(f, 0, 3, NULL);
    memcpy(snap, f, sizeof(*f));
    assert_int_equal(lslam_map_load(f, g_buf, len, &why), LSLAM_ERR_STATE);
    assert_memory_equal(f, snap, sizeof(*f));
    /* lslam-paper: no map to start from; not initialised */
    ring_params2(&p, LSLAM_FILTER_LSLAM_PAPER);
    assert_int_equal(lslam_init(f, &p, &start, 5), LSLAM_OK);
    assert_int_equal(lslam_map_load(f, g_buf, len, &why), LSLAM_ERR_ARG);
    lslam_filter_t *u = new_filter();
    assert_int_equal(lslam_map_load(u, g_buf, len, &why), LSLAM_ERR_STATE);
    free(u);
    free(f);
    free(snap);
}

/* the 6-DoF ring's map (helpers3.h: RING landmarks, ids 0 .. RING - 1) with a 0.05 m sd */
static size_t ring3_map(int n, uint8_t *buf)
{
    lslam_map_landmark_t lm[RING];
    for (int j = 0; j < n; j++) {
        const float a = 6.2831853f * (float)j / RING;
        memset(&lm[j], 0, sizeof(lm[j]));
        lm[j].id = (uint32_t)j;
        lm[j].m[0] = k_p0[0] + 4.5f * cosf(a);
        lm[j].m[1] = k_p0[1] + 3.0f + 4.5f * sinf(a);
        lm[j].m[2] = k_p0[2] + 0.5f * (float)(j % 3);
        lm[j].P[0] = lm[j].P[3] = lm[j].P[5] = 0.0025f;
        lm[j].confirmed = 1u;
    }
    size_t len = 0;
    assert_int_equal(lslam_map_encode(3, lm, (uint16_t)n, buf, sizeof(g_buf), &len), LSLAM_OK);
    return len;
}

typedef struct {
    double worst;
} ring3_err_t;

/* the position after step k against the circle the ring drive flies (radius 3 m at 0.5 m/s, in
 * the x-z plane: banked 90 deg, the vehicle pitches round) */
static void ring3_error(lslam3_filter_t *f, int k, void *ctx)
{
    ring3_err_t *e = ctx;
    float p[3], R[9];
    assert_int_equal(lslam3_estimate(f, p, R), LSLAM_OK);
    const double wt = (0.5 / 3.0) * 0.2 * k;
    const double t[3] = {k_p0[0] + 3.0 * sin(wt), k_p0[1], k_p0[2] - 3.0 + 3.0 * cos(wt)};
    const double d = sqrt((p[0] - t[0]) * (p[0] - t[0]) + (p[1] - t[1]) * (p[1] - t[1]) + (p[2] - t[2]) * (p[2] - t[2]));
    e->worst = d > e->worst ? d : e->worst;
}

/* a 6-DoF filter started on a map (every kind): its landmarks as the map has them, written back
 * to the same bytes; localising (no new landmark; what the map lacks counted unmapped) it flies
 * the ring near the truth; mapping on, it adds landmarks after the map's ids; a planar map, or a
 * map after a scan, refused with the filter unchanged */
static void a_6dof_filter_starts_on_a_map(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3(), *snap = new_filter3();
    const lslam_filter_kind_t kinds[4] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_EXACT, LSLAM_FILTER_FASTSLAM1,
                                          LSLAM_FILTER_FASTSLAM2};
    for (int v = 0; v < 4; v++) {
        for (int localise = 1; localise >= 0; localise--) {
            const int nmap = 16; /* of the 24 */
            const size_t len = ring3_map(nmap, g_buf);
            lslam3_params_t prm;
            ring_params(&prm, kinds[v]);
            prm.n_particles = 6;
            prm.known_association = 0;
            prm.localise = (uint8_t)localise;
            assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 4), LSLAM_OK);
            lslam_map_error_t why = LSLAM_MAP_CRC;
            assert_int_equal(lslam3_map_load(f, g_buf, len, &why), LSLAM_OK);
            assert_int_equal(why, LSLAM_MAP_OK);
            size_t l2 = 0;
            assert_int_equal(lslam3_map_write(f, 5, g_again, sizeof(g_again), &l2), LSLAM_OK);
            assert_int_equal(l2, len);
            assert_memory_equal(g_again, g_buf, len);
            ring3_err_t e = {0.0};
            ring_drive(f, 60, 0, ring3_error, &e);
            const lslam3_counters_t *c = lslam3_counters(f);
            const uint16_t best = lslam3_best_particle(f);
            print_message("  %s, %s on 16 of 24 landmarks: worst error %.3f m, %u landmarks, %u unmapped\n",
                          lslam_filter_name(kinds[v]), localise ? "localising" : "mapping on", e.worst,
                          lslam3_landmark_count(f, best), c->unmapped);
            if (localise) {
                assert_int_equal(c->new_landmarks, 0);
                assert_int_equal(lslam3_landmark_count(f, best), nmap);
                assert_true(c->unmapped > 0u);
                assert_true(e.worst < 0.3);
            } else {
                assert_int_equal(c->unmapped, 0);
                assert_true(lslam3_landmark_count(f, best) > nmap);
                for (uint16_t l = (uint16_t)nmap; l < lslam3_landmark_count(f, best); l++) {
                    uint32_t id;
                    assert_int_equal(lslam3_landmark_get(f, best, l, NULL, NULL, &id), LSLAM_OK);
                    assert_true(id >= (uint32_t)nmap);
                }
            }
        }
    }
    /* refused: a planar map; after a scan */
    lslam3_params_t prm;
    ring_params(&prm, LSLAM_FILTER_LSLAM);
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 4), LSLAM_OK);
    memcpy(snap, f, sizeof(*f));
    lslam_map_landmark_t lm2;
    memset(&lm2, 0, sizeof(lm2));
    lm2.P[0] = lm2.P[2] = 1.0f;
    size_t l2 = 0;
    assert_int_equal(lslam_map_encode(2, &lm2, 1, g_again, sizeof(g_again), &l2), LSLAM_OK);
    lslam_map_error_t why = LSLAM_MAP_OK;
    assert_int_equal(lslam3_map_load(f, g_again, l2, &why), LSLAM_ERR_NUMERIC);
    assert_int_equal(why, LSLAM_MAP_KIND);
    assert_memory_equal(f, snap, sizeof(*f));
    ring_drive(f, 2, 0, NULL, NULL);
    memcpy(snap, f, sizeof(*f));
    const size_t len = ring3_map(4, g_buf);
    assert_int_equal(lslam3_map_load(f, g_buf, len, &why), LSLAM_ERR_STATE);
    assert_memory_equal(f, snap, sizeof(*f));
    free(f);
    free(snap);
}

/* a global start (lslam_spread): every position drawn over the rectangle and the heading over the
 * whole circle, the same spread for a seed, another for another seed, the weights equal; where the
 * filter keeps the position as a Gaussian (L-SLAM, FastSLAM 2.0) each particle's covers its cell
 * of (x, y, heading) - side n^(-1/3) of the rectangle's, the variance of a uniform draw over it -
 * where it samples it (FastSLAM 1.0) the position is exact; on the ring's map a spread of 0.5 m
 * localises; refused after a scan, with bounds out of order or not finite */
static void a_global_start_spreads_the_particles(void **state)
{
    (void)state;
    lslam_filter_t *f = new_filter(), *g = new_filter();
    const lslam_pose_t start = {0.0f, 0.0f, 0.0f};
    lslam_params_t p;
    const float lo[3] = {-3.0f, 1.0f, -3.1415927f}, hi[3] = {2.0f, 1.5f, 3.1415927f};
    const lslam_filter_kind_t kinds[3] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_FASTSLAM2, LSLAM_FILTER_FASTSLAM1};
    const double cell2 = pow((double)LSLAM_MAX_PARTICLES, -2.0 / 3.0); /* a cell's side squared, as a share */
    for (int v = 0; v < 3; v++) {
        ring_params2(&p, kinds[v]);
        p.n_particles = LSLAM_MAX_PARTICLES;
        p.localise = 1;
        assert_int_equal(lslam_init(f, &p, &start, 5), LSLAM_OK);
        assert_int_equal(lslam_spread(f, lo, hi), LSLAM_OK);
        int quadrant[4] = {0, 0, 0, 0};
        double mx = 0.0, sx = 0.0;
        for (uint16_t i = 0; i < p.n_particles; i++) {
            lslam_pose_t q;
            float P[3];
            assert_int_equal(lslam_particle_pose(f, i, &q), LSLAM_OK);
            assert_int_equal(lslam_particle_pos_cov(f, i, P), LSLAM_OK);
            assert_true(q.x_m >= lo[0] && q.x_m <= hi[0] && q.y_m >= lo[1] && q.y_m <= hi[1]);
            assert_true(q.phi_rad > -3.1416f && q.phi_rad <= 3.1416f);
            quadrant[(int)floor((q.phi_rad + M_PI) / (M_PI / 2)) & 3]++;
            mx += q.x_m;
            sx += (q.x_m + 0.5) * (q.x_m + 0.5);
            assert_float_equal(f->pf.logw[i], 0.0, 0.0);
            if (kinds[v] != LSLAM_FILTER_FASTSLAM1) {
                assert_float_equal(P[0], 25.0 / 12.0 * cell2, 1e-6); /* 5 m and 0.5 m wide */
                assert_float_equal(P[1], 0.0, 0.0);
                assert_float_equal(P[2], 0.25 / 12.0 * cell2, 1e-7);
            } else {
                assert_float_equal(P[0] + P[2], 0.0, 0.0);
            }
        }
        for (int k = 0; k < 4; k++) assert_true(quadrant[k] > (int)p.n_particles / 8); /* the whole circle */
        /* drawn over the rectangle: the mean near its centre, the spread its width's */
        assert_true(fabs(mx / p.n_particles - (-0.5)) < 0.6);
        assert_true(fabs(sx / p.n_particles - 25.0 / 12.0) < 0.7);
        lslam_pose_t mean;
        assert_int_equal(lslam_estimate(f, &mean, NULL), LSLAM_OK); /* the filters' own positions moved too */
        assert_true(mean.y_m >= lo[1] && mean.y_m <= hi[1] && fabs(mean.x_m - (-0.5)) < 0.6);
        assert_int_equal(lslam_init(g, &p, &start, 5), LSLAM_OK);
        assert_int_equal(lslam_spread(g, lo, hi), LSLAM_OK);
        assert_memory_equal(f->particle[7].pose, g->particle[7].pose, sizeof(f->particle[7].pose)); /* a seed: one spread */
        assert_int_equal(lslam_init(g, &p, &start, 6), LSLAM_OK);
        assert_int_equal(lslam_spread(g, lo, hi), LSLAM_OK);
        assert_true(memcmp(f->particle[7].pose, g->particle[7].pose, sizeof(f->particle[7].pose)) != 0);
    }
    ring_params2(&p, LSLAM_FILTER_LSLAM);
    p.n_particles = LSLAM_MAX_PARTICLES;
    p.localise = 1;
    /* localising on the ring's map from a spread of +-0.5 m about the truth and the heading circle
     * (the start given to init 3.6 m off: the spread replaces it): the best particle ends near
     * the truth */
    const size_t len = ring_map(0xffffu, g_buf);
    const float lo2[3] = {-0.5f, -0.5f, -4.0f}, hi2[3] = {0.5f, 0.5f, 4.0f}; /* wider than the circle: the circle */
    const lslam_pose_t off = {3.0f, -2.0f, 1.0f};
    assert_int_equal(lslam_init(f, &p, &off, 5), LSLAM_OK);
    assert_int_equal(lslam_map_load(f, g_buf, len, NULL), LSLAM_OK);
    assert_int_equal(lslam_spread(f, lo2, hi2), LSLAM_OK);
    static float est[STEPS2][3];
    planar_ring_drive(f, 0, STEPS2, est);
    double t[3];
    planar_ring_truth(STEPS2 - 2, t);
    const double e = hypot(est[STEPS2 - 2][0] - t[0], est[STEPS2 - 2][1] - t[1]);
    print_message("  a spread of +-0.5 m and the heading circle, %u particles: final error %.3f m\n",
                  (unsigned)p.n_particles, e);
    assert_true(e < 0.3);
    /* a heading known within an interval: the start's turned by [-0.1, 0.2] rad, both ends reached */
    const lslam_pose_t headed = {0.0f, 0.0f, 3.0f};
    const float lo3[3] = {0.0f, 0.0f, -0.1f}, hi3[3] = {0.0f, 0.0f, 0.2f};
    assert_int_equal(lslam_init(g, &p, &headed, 5), LSLAM_OK);
    assert_int_equal(lslam_spread(g, lo3, hi3), LSLAM_OK);
    int low = 0, high = 0;
    for (uint16_t i = 0; i < p.n_particles; i++) {
        lslam_pose_t q;
        assert_int_equal(lslam_particle_pose(g, i, &q), LSLAM_OK);
        const double turn = atan2(sin(q.phi_rad - 3.0), cos(q.phi_rad - 3.0)); /* across the wrap at pi */
        assert_true(turn >= -0.1 - 1e-5 && turn <= 0.2 + 1e-5);
        low += turn < 0.05;
        high += turn >= 0.05;
        assert_float_equal(q.x_m, 0.0, 0.0);
    }
    assert_true(low > (int)p.n_particles / 4 && high > (int)p.n_particles / 4);
    /* refused */
    const float bad_lo[3] = {1.0f, 0.0f, 0.0f}, nan_hi[3] = {NAN, 1.0f, 0.0f}, bad_turn[3] = {-3.0f, 1.0f, 0.5f};
    const float inf_turn[3] = {2.0f, 1.5f, INFINITY};
    assert_int_equal(lslam_spread(f, lo, hi), LSLAM_ERR_STATE); /* after the scans */
    assert_int_equal(lslam_init(f, &p, &start, 5), LSLAM_OK);
    assert_int_equal(lslam_spread(f, bad_lo, lo), LSLAM_ERR_NUMERIC);
    assert_int_equal(lslam_spread(f, lo, nan_hi), LSLAM_ERR_NUMERIC);
    assert_int_equal(lslam_spread(f, bad_turn, hi3), LSLAM_ERR_NUMERIC); /* the turn's bounds out of order */
    assert_int_equal(lslam_spread(f, lo, inf_turn), LSLAM_ERR_NUMERIC);
    assert_int_equal(lslam_spread(NULL, lo, hi), LSLAM_ERR_ARG);
    free(f);
    free(g);
}

/* a 6-DoF global start (lslam3_spread): the rotation the start's turned about the vertical only
 * (its pitch and roll kept: the third row of R unchanged), the turn over the circle or within a
 * given interval, the same spread for a seed; the position where the filter keeps it as a
 * Gaussian (lslam, lslam-exact, FastSLAM 2.0) the box's mean and variance - which the first scan
 * of a mapped landmark narrows - and where it samples it (FastSLAM 1.0) a draw in the box;
 * refused after a scan, with bounds out of order or not finite */
static void a_6dof_global_start_spreads_the_particles(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3(), *g = new_filter3();
    lslam3_params_t prm;
    /* a start pitched 0.3 rad and rolled 0.2 rad, heading 1 rad */
    const float cp = cosf(0.3f), sp = sinf(0.3f), cr = cosf(0.2f), sr = sinf(0.2f), cy = cosf(1.0f), sy = sinf(1.0f);
    const float R0[9] = {cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
                         sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
                         -sp,     cp * sr,                cp * cr};
    const float lo[4] = {-1.0f, 0.0f, 2.0f, -3.1415927f}, hi[4] = {1.0f, 1.0f, 2.8f, 3.1415927f}; /* the start outside */
    const double var[3] = {4.0 / 12.0, 1.0 / 12.0, 0.64 / 12.0};
    const double cell2 = pow((double)LSLAM_MAX_PARTICLES, -2.0 / 4.0); /* (x, y, z, heading): n^(-1/4) a side */
    const lslam_filter_kind_t kinds[4] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_EXACT, LSLAM_FILTER_FASTSLAM2,
                                          LSLAM_FILTER_FASTSLAM1};
    const size_t len = ring3_map(RING, g_buf);
    for (int v = 0; v < 4; v++) {
        ring_params(&prm, kinds[v]);
        prm.n_particles = LSLAM_MAX_PARTICLES;
        prm.known_association = 0;
        prm.localise = 1;
        const int gauss = kinds[v] != LSLAM_FILTER_FASTSLAM1;
        assert_int_equal(lslam3_init(f, &prm, k_p0, R0, 5), LSLAM_OK);
        assert_int_equal(lslam3_spread(f, lo, hi), LSLAM_OK);
        int quadrant[4] = {0, 0, 0, 0};
        double ss[3] = {0, 0, 0};
        for (uint16_t i = 0; i < prm.n_particles; i++) {
            float p[3], P[6], R[9];
            assert_int_equal(lslam3_particle_pose(f, i, p, P, R), LSLAM_OK);
            for (int c = 0; c < 3; c++) {
                assert_true(p[c] >= lo[c] && p[c] <= hi[c]);
                const double d = p[c] - 0.5 * (lo[c] + hi[c]);
                ss[c] += d * d;
            }
            if (gauss) {
                assert_float_equal(P[0], var[0] * cell2, 1e-6);
                assert_float_equal(P[3], var[1] * cell2, 1e-6);
                assert_float_equal(P[5], var[2] * cell2, 1e-6);
                assert_float_equal(P[1], 0.0, 0.0);
            } else {
                assert_float_equal(P[0] + P[3] + P[5], 0.0, 0.0);
            }
            for (int c = 0; c < 3; c++) assert_float_equal(R[6 + c], R0[6 + c], 1e-5); /* pitch and roll kept */
            for (int a = 0; a < 3; a++) {
                for (int b = 0; b < 3; b++) {
                    const double d = R[a] * R[b] + R[3 + a] * R[3 + b] + R[6 + a] * R[6 + b];
                    assert_float_equal(d, a == b ? 1.0 : 0.0, 1e-5); /* a rotation */
                }
            }
            const double turn = atan2(R[3], R[0]) - 1.0;
            quadrant[(int)floor((atan2(sin(turn), cos(turn)) + M_PI) / (M_PI / 2)) & 3]++;
            assert_float_equal(lslam3_log_weight(f, i), 0.0, 0.0);
        }
        for (int k = 0; k < 4; k++) assert_true(quadrant[k] > (int)prm.n_particles / 8); /* the whole circle */
        for (int c = 0; c < 3; c++) assert_true(fabs(ss[c] / prm.n_particles - var[c]) < 0.5 * var[c]); /* drawn over the box */
        assert_int_equal(lslam3_init(g, &prm, k_p0, R0, 5), LSLAM_OK);
        assert_int_equal(lslam3_spread(g, lo, hi), LSLAM_OK);
        float pf[3], Rf[9], pg[3], Rg[9]; /* a seed: one spread */
        assert_int_equal(lslam3_particle_pose(f, 9, pf, NULL, Rf), LSLAM_OK);
        assert_int_equal(lslam3_particle_pose(g, 9, pg, NULL, Rg), LSLAM_OK);
        assert_memory_equal(pf, pg, sizeof(pf));
        assert_memory_equal(Rf, Rg, sizeof(Rf));
        /* on the ring's map, about the truth: the first scan narrows the Gaussian's position */
        const float lo3[4] = {k_p0[0] - 1.0f, k_p0[1] - 1.0f, k_p0[2] - 1.0f, -0.1f};
        const float hi3[4] = {k_p0[0] + 1.0f, k_p0[1] + 1.0f, k_p0[2] + 1.0f, 0.1f};
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 5), LSLAM_OK);
        assert_int_equal(lslam3_map_load(f, g_buf, len, NULL), LSLAM_OK);
        assert_int_equal(lslam3_spread(f, lo3, hi3), LSLAM_OK);
        ring_drive(f, 1, 0, NULL, NULL);
        if (gauss) {
            float P[6];
            assert_int_equal(lslam3_particle_pose(f, 0, NULL, P, NULL), LSLAM_OK);
            print_message("  %s: the position's variance %.4f m^2 a side before the first scan, %.4f %.4f %.4f after\n",
                          lslam_filter_name(kinds[v]), 4.0 / 12.0 * cell2, (double)P[0], (double)P[3], (double)P[5]);
            assert_true(P[0] + P[3] + P[5] < 0.75 * 3.0 * 4.0 / 12.0 * cell2);
        }
    }
    /* a turn within [0.1, 0.3] rad */
    const float lo2[4] = {0.0f, 0.0f, 0.0f, 0.1f}, hi2[4] = {0.0f, 0.0f, 0.0f, 0.3f};
    assert_int_equal(lslam3_init(g, &prm, k_p0, R0, 5), LSLAM_OK);
    assert_int_equal(lslam3_spread(g, lo2, hi2), LSLAM_OK);
    int low = 0;
    for (uint16_t i = 0; i < prm.n_particles; i++) {
        float R[9];
        assert_int_equal(lslam3_particle_pose(g, i, NULL, NULL, R), LSLAM_OK);
        const double turn = atan2(R[3], R[0]) - 1.0;
        assert_true(turn >= 0.1 - 1e-4 && turn <= 0.3 + 1e-4);
        low += turn < 0.2;
    }
    assert_true(low > (int)prm.n_particles / 4 && low < 3 * (int)prm.n_particles / 4);
    /* refused */
    const float bad[4] = {1.0f, 0.0f, 2.0f, 0.0f}, nan4[4] = {-1.0f, 0.0f, 2.0f, NAN};
    ring_drive(g, 1, 0, NULL, NULL);
    assert_int_equal(lslam3_spread(g, lo, hi), LSLAM_ERR_STATE); /* after a scan */
    assert_int_equal(lslam3_init(f, &prm, k_p0, R0, 5), LSLAM_OK);
    assert_int_equal(lslam3_spread(f, bad, lo), LSLAM_ERR_NUMERIC);
    assert_int_equal(lslam3_spread(f, nan4, hi), LSLAM_ERR_NUMERIC);
    assert_int_equal(lslam3_spread(f, hi2, lo2), LSLAM_ERR_NUMERIC); /* the turn out of order */
    assert_int_equal(lslam3_spread(NULL, lo, hi), LSLAM_ERR_ARG);
    free(f);
    free(g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_crc_is_the_standard_one),
        cmocka_unit_test(a_planar_map_round_trips),
        cmocka_unit_test(a_6dof_map_round_trips),
        cmocka_unit_test(a_map_keeps_the_sightings),
        cmocka_unit_test(foreign_maps_are_refused_with_their_cause),
        cmocka_unit_test(a_filter_starts_on_a_map),
        cmocka_unit_test(a_refused_map_leaves_the_filter_as_it_was),
        cmocka_unit_test(a_6dof_filter_starts_on_a_map),
        cmocka_unit_test(a_global_start_spreads_the_particles),
        cmocka_unit_test(a_6dof_global_start_spreads_the_particles),
    };
    return cmocka_run_group_tests_name("mapio", tests, NULL, NULL);
}
