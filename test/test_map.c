/* The landmark pool of a planar particle (src/map.c): every landmark filed in the grid cell of its
 * estimate, the tentative landmarks' life cycle (confirmed after promote_hits sightings, deleted
 * after delete_misses misses where the particle expects to see them or when not confirmed within
 * promote_scans scans of the first sighting, the oldest evicted from a full list) with the grid and the list consistent through the deletions. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include <cmocka.h>

#include "helpers.h"
#include "internal.h"

static const lslam_pose_t k_start = {0.0f, 0.0f, 0.0f};

/* every landmark of every particle is filed in the grid cell of its current estimate (the
 * association searches the grid): landmarks whose estimates cross cell boundaries as they are
 * updated, in every variant */
static void landmarks_are_filed_at_their_estimates(void **state)
{
    lslam_filter_t *f = *state;
    for (int k = 0; k < LSLAM_FILTER_COUNT; k++) {
        lslam_params_t p;
        bicycle_params(&p, (lslam_filter_kind_t)k, 3);
        p.search_radius_m = 2.0f; /* cells of 2 m: the first sightings below are 0.4 m off, across x = 10, y = 6 */
        assert_int_equal(lslam_init(f, &p, &k_start, 2), LSLAM_OK);
        const double pose[3] = {0, 0, 0};
        int crossed = 0;
        for (int scan = 0; scan < 12; scan++) {
            const double off = scan == 0 ? 0.2 : -0.2;
            lslam_obs_t o[2] = {obs_of(pose, 10.0 + off, 4.0, LSLAM_ID_UNKNOWN),
                                obs_of(pose, 14.0, 6.0 + off, LSLAM_ID_UNKNOWN)};
            assert_int_equal(lslam_control(f, scan * 100000, 0.0f, 0.0f), LSLAM_OK);
            assert_int_equal(lslam_observe(f, scan * 100000, o, 2, NULL), LSLAM_OK);
            for (uint16_t i = 0; i < p.n_particles; i++) {
                const lslam_particle_t *pt = &f->particle[i];
                assert_int_equal(pt->n_lm, 2);
                for (uint16_t l = 0; l < pt->n_lm; l++) {
                    float q[2];
                    lslam_lm_pos(f, pt, l, q);
                    assert_int_equal(pt->lm[l].cx, lslam_grid_cell(f, q[0]));
                    assert_int_equal(pt->lm[l].cy, lslam_grid_cell(f, q[1]));
                    crossed += (l == 0 && q[0] < 10.0f) || (l == 1 && q[1] < 6.0f);
                    int found = 0;
                    for (uint16_t j = pt->grid[lslam_grid_bucket(pt->lm[l].cx, pt->lm[l].cy)]; j != LSLAM_NONE;
                         j = pt->lm[j].next)
                        found += j == l;
                    assert_int_equal(found, 1);
                }
            }
        }
        assert_true(crossed > 0);
    }
}

/* the tentative list's invariants: every tentative landmark listed once, nothing else listed;
 * the dense filter's slots (L-SLAM): each slot in use names a landmark that names it back, and
 * every landmark with a slot is named by it (a deletion released its slot) */
static void tentatives_listed(const lslam_particle_t *pt)
{
    check_slots(pt);
    uint16_t unconfirmed = 0;
    for (uint16_t l = 0; l < pt->n_lm; l++) {
        int listed = 0;
        for (uint16_t i = 0; i < pt->n_tent; i++) listed += pt->tent[i] == l;
        assert_int_equal(listed, pt->lm[l].confirmed ? 0 : 1);
        unconfirmed += pt->lm[l].confirmed == 0u;
    }
    assert_int_equal(unconfirmed, pt->n_tent);
}

/* the life cycle of a tentative landmark (promote_hits 3, delete_misses 2): seen 3 times it is
 * confirmed (promoted); seen once and then missed twice where the particle expects to see it, it
 * is deleted (a sighting between two misses starts the count over); missed where it cannot be
 * seen (beyond the range less the margin, or nearer the field of view's edge than the margin) it
 * stays; the grid and the list stay consistent through the deletions' swaps; a
 * confirmed landmark is never deleted by misses. Every variant (the deletion releases a dense
 * slot) */
static void tentative_landmarks_are_confirmed_or_deleted(void **state)
{
    lslam_filter_t *f = *state;
    for (int k = 0; k < LSLAM_FILTER_COUNT; k++) {
        lslam_params_t p;
        bicycle_params(&p, (lslam_filter_kind_t)k, 2);
        p.fov_rad = 3.1415927f;
        p.promote_hits = 3;
        p.delete_misses = 2;
        p.known_association = 1;
        assert_int_equal(lslam_init(f, &p, &k_start, 2), LSLAM_OK);
        const double pose[3] = {0, 0, 0};
        /* the vehicle stands still: A (seen 3 times), B (once), C (twice), E (seen, missed, seen)
         * in view; D at 29.5 m, beyond max_range less the margin */
        const lslam_obs_t A = obs_of(pose, 10.0, 2.0, 1), B = obs_of(pose, 12.0, -5.0, 2), C = obs_of(pose, 6.0, 8.0, 3),
                          D = obs_of(pose, 29.5, 0.5, 4), E = obs_of(pose, 8.0, -3.0, 5);
        /* G at 88 deg, 10 m: inside the 180 deg field of view but within the margin (1 m at 10 m:
         * 5.7 deg) of its edge - never counted a miss, like D */
        const lslam_obs_t G = obs_of(pose, 10.0 * cos(88.0 * M_PI / 180.0), 10.0 * sin(88.0 * M_PI / 180.0), 6);
        assert_int_equal(lslam_control(f, 0, 0.0f, 0.0f), LSLAM_OK);
        const lslam_obs_t s1[6] = {A, B, C, D, E, G};
        assert_int_equal(lslam_observe(f, 0, s1, 6, NULL), LSLAM_OK);
        for (uint16_t i = 0; i < p.n_particles; i++) {
            assert_int_equal(f->particle[i].n_tent, 6);
            tentatives_listed(&f->particle[i]);
        }
        const lslam_obs_t s2[2] = {A, C};
        assert_int_equal(lslam_observe(f, 100000, s2, 2, NULL), LSLAM_OK); /* B, E missed once; D beyond */
        assert_int_equal(f->cnt.deleted, 0);
        const lslam_obs_t s3[2] = {A, E};
        assert_int_equal(lslam_observe(f, 200000, s3, 2, NULL), LSLAM_OK); /* A's third: confirmed; B gone */
        const lslam_counters_t *c = &f->cnt;
        assert_int_equal(c->promoted, p.n_particles);
        assert_int_equal(c->deleted, p.n_particles); /* B; C missed once; E seen again */
        for (uint16_t i = 0; i < p.n_particles; i++) {
            const lslam_particle_t *pt = &f->particle[i];
            assert_int_equal(pt->n_lm, 5);
            tentatives_listed(pt);
            uint32_t ids = 0;
            for (uint16_t l = 0; l < pt->n_lm; l++) {
                ids |= 1u << pt->lm[l].id;
                assert_int_equal(pt->lm[l].confirmed, pt->lm[l].id == 1u);
                int found = 0; /* filed in the grid once, at its cell */
                for (uint16_t j = pt->grid[lslam_grid_bucket(pt->lm[l].cx, pt->lm[l].cy)]; j != LSLAM_NONE;
                     j = pt->lm[j].next)
                    found += j == l;
                assert_int_equal(found, 1);
            }
            assert_int_equal(ids, (1u << 1) | (1u << 3) | (1u << 4) | (1u << 5) | (1u << 6)); /* B deleted */
        }
        /* C missed a second time: deleted; E missed once since it was seen again (its misses
         * start over): kept; then E's second: deleted; A (confirmed) missed as often: kept; D never */
        const uint32_t left[2] = {(1u << 1) | (1u << 4) | (1u << 5) | (1u << 6), (1u << 1) | (1u << 4) | (1u << 6)};
        for (int s = 0; s < 2; s++) {
            assert_int_equal(lslam_observe(f, (3 + s) * 100000, NULL, 0, NULL), LSLAM_OK);
            for (uint16_t i = 0; i < p.n_particles; i++) {
                const lslam_particle_t *pt = &f->particle[i];
                tentatives_listed(pt);
                uint32_t ids = 0;
                for (uint16_t l = 0; l < pt->n_lm; l++) ids |= 1u << pt->lm[l].id;
                assert_int_equal(ids, left[s]);
            }
        }
        assert_int_equal(c->deleted, 3u * p.n_particles);
    }
}

/* k sightings within m scans (promote_hits 3, promote_scans 4, no deletion by misses): a tentative
 * landmark ages by one at every scan from its first sighting, wherever it is, and is deleted when
 * it reaches promote_scans unconfirmed - in view and unseen (B), seen now and then but too seldom
 * (C), at the footprint's edge where misses do not count (D, from its first sighting at scan 1),
 * driven past (F: behind the vehicle after scan 0, where no miss counts either); one confirmed in
 * time (A) stays. Every variant; with promote_scans 0 the same scans delete nothing */
static void tentative_landmarks_expire_unconfirmed(void **state)
{
    lslam_filter_t *f = *state;
    for (int k = 0; k < LSLAM_FILTER_COUNT; k++) {
        for (int window = 0; window < 2; window++) {
            lslam_params_t p;
            bicycle_params(&p, (lslam_filter_kind_t)k, 2);
            p.fov_rad = 3.1415927f;
            p.promote_hits = 3;
            p.delete_misses = 0;
            p.promote_scans = window ? 4 : 0;
            p.known_association = 1;
            assert_int_equal(lslam_init(f, &p, &k_start, 2), LSLAM_OK);
            /* scan 0 from the start, then 4 m ahead (40 m/s for 0.1 s) and standing */
            const double p0[3] = {0, 0, 0}, p1[3] = {4, 0, 0};
            const lslam_obs_t s0[4] = {obs_of(p0, 10.0, 2.0, 1), obs_of(p0, 12.0, -5.0, 2), obs_of(p0, 6.0, 8.0, 3),
                                       obs_of(p0, 2.0, 5.0, 5)};
            const lslam_obs_t s1[3] = {obs_of(p1, 10.0, 2.0, 1), obs_of(p1, 12.0, -5.0, 2), obs_of(p1, 33.5, 0.5, 4)};
            const lslam_obs_t s2[1] = {obs_of(p1, 10.0, 2.0, 1)}, s3[1] = {obs_of(p1, 6.0, 8.0, 3)};
            const lslam_obs_t *scans[6] = {s0, s1, s2, s3, NULL, NULL};
            const uint16_t counts[6] = {4, 3, 1, 1, 0, 0};
            /* the ids left after each scan (A 1, B 2, C 3, D 4, F 5), with the window and without */
            const uint32_t A = 1u << 1, B = 1u << 2, C = 1u << 3, D = 1u << 4, F = 1u << 5;
            const uint32_t with[6] = {A | B | C | F, A | B | C | D | F, A | B | C | D | F, A | D, A, A};
            const uint32_t without[6] = {A | B | C | F, A | B | C | D | F, A | B | C | D | F, A | B | C | D | F,
                                         A | B | C | D | F, A | B | C | D | F};
            assert_int_equal(lslam_control(f, 0, 40.0f, 0.0f), LSLAM_OK);
            for (int s = 0; s < 6; s++) {
                if (s == 1) {
                    assert_int_equal(lslam_control(f, 100000, 0.0f, 0.0f), LSLAM_OK);
                }
                assert_int_equal(lslam_observe(f, s * 100000, scans[s], counts[s], NULL), LSLAM_OK);
                for (uint16_t i = 0; i < p.n_particles; i++) {
                    const lslam_particle_t *pt = &f->particle[i];
                    tentatives_listed(pt);
                    uint32_t ids = 0;
                    for (uint16_t l = 0; l < pt->n_lm; l++) {
                        ids |= 1u << pt->lm[l].id;
                        int found = 0; /* filed in the grid once, at its cell */
                        for (uint16_t j = pt->grid[lslam_grid_bucket(pt->lm[l].cx, pt->lm[l].cy)]; j != LSLAM_NONE;
                             j = pt->lm[j].next)
                            found += j == l;
                        assert_int_equal(found, 1);
                        assert_int_equal(pt->lm[l].confirmed, s >= 2 && pt->lm[l].id == 1u);
                    }
                    assert_int_equal(ids, window ? with[s] : without[s]);
                }
            }
            assert_int_equal(f->cnt.promoted, p.n_particles);
            assert_int_equal(f->cnt.deleted, window ? 4u * p.n_particles : 0u);
        }
    }
}

/* a full tentative list is kept from stopping the mapping: past 3/4 of LSLAM_MAX_TENTATIVE the
 * tentative landmarks seen longest ago are evicted (never one seen in this scan), counted */
static void a_full_tentative_list_evicts_the_oldest(void **state)
{
    lslam_filter_t *f = *state;
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_FASTSLAM1, 1);
    p.promote_hits = 3;
    p.delete_misses = 0; /* no negative evidence: only the eviction makes room */
    p.known_association = 1;
    assert_int_equal(lslam_init(f, &p, &k_start, 2), LSLAM_OK);
    assert_int_equal(lslam_control(f, 0, 0.0f, 0.0f), LSLAM_OK);
    const double pose[3] = {0, 0, 0};
    const uint16_t keep = (uint16_t)(LSLAM_MAX_TENTATIVE - (LSLAM_MAX_TENTATIVE >= 8 ? LSLAM_MAX_TENTATIVE / 4 : 1));
    uint32_t id = 0;
    for (int s = 0; s < 40 && id < 3u * LSLAM_MAX_TENTATIVE; s++) {
        lslam_obs_t o[8];
        for (int q = 0; q < 8; q++, id++) {
            const double a = 0.37 * id, r = 3.0 + (double)(id % 20);
            o[q] = obs_of(pose, r * cos(a), r * sin(a), id);
        }
        assert_int_equal(lslam_observe(f, s * 100000, o, 8, NULL), LSLAM_OK);
        const lslam_particle_t *pt = &f->particle[0];
        assert_true(pt->n_tent <= keep);
        tentatives_listed(pt);
        for (uint32_t q = id - 8u; q < id; q++) { /* this scan's landmarks all kept */
            int found = 0;
            for (uint16_t l = 0; l < pt->n_lm; l++) found += pt->lm[l].id == q;
            assert_int_equal(found, 1);
        }
        for (uint16_t l = 0; l < pt->n_lm; l++) { /* the oldest gone first */
            assert_true(f->scan - pt->lm[l].last_seen <= (uint32_t)(keep / 8 + 1));
        }
    }
    assert_true(f->cnt.evicted > 0);
    assert_int_equal(f->cnt.evicted + f->particle[0].n_lm, id);
}

/* a landmark of pt within 0.15 m of (x, y): its index, else -1 */
static int lm_at(const lslam_filter_t *f, const lslam_particle_t *pt, double x, double y)
{
    for (uint16_t l = 0; l < pt->n_lm; l++) {
        float q[2];
        lslam_lm_pos(f, pt, l, q);
        if (hypot(q[0] - x, q[1] - y) < 0.15) return (int)l;
    }
    return -1;
}

/* Retirement (retire_misses 3; the flags' memory full of set bits at the start, as a filter's
 * scratch may come): a confirmed landmark contradicted - an observation within
 * retire_chi2 of it went to another landmark - in 3 scans since its last sighting is deleted,
 * not in 2; a sighting starts the count over; two observations against it in one scan count
 * once; an ignored observation near it (the band) shields it; one no observation comes near (I)
 * is never contradicted, nor is A2 while nothing is seen near it; two deleted in one scan, one of
 * them the pool's last record, leave the grid, the slots and the list consistent. Every variant;
 * retire_misses 0 deletes nothing; the same with every landmark confirmed at its second
 * sighting (promote_hits 2), and a
 * tentative landmark D beside B (seen once, near B's sightings) left to its own rule: not
 * contradicted, deleted at its window (promote_scans 5), not sooner, not never; and nothing
 * retired while localising on the map the first scan made (localise set after it). The vehicle stands at the origin: A (10, 0) between B 0.45 m
 * beyond it and C 0.45 m short of it (d^2 about 10 from either's sightings: near A, past the gate
 * 4), A2 / B2 the same pair at (0, 12), S / T at 8 m, -30 deg, and a shielding sighting 0.35 m
 * short of S (d^2 about 6: ignored, in the band 4 .. 30) */
static void contradicted_landmarks_are_retired(void **state)
{
    lslam_filter_t *f = *state;
    for (int k = 0; k < LSLAM_FILTER_COUNT; k++) {
        for (int run = 0; run < 5; run++) {
            const int localising = run == 4;
            const int on = localising ? 0 : run; /* localising: retire_misses 3, nothing retired */
            const int promote = 1 + on / 2;
            lslam_params_t p;
            bicycle_params(&p, (lslam_filter_kind_t)k, 2);
            p.promote_hits = (uint8_t)promote;
            p.promote_scans = 5;
            p.gate_chi2 = 4.0f;
            p.new_chi2 = 30.0f;
            p.retire_chi2 = 30.0f;
            p.retire_misses = on % 2 || localising ? 3u : 0u;
            assert_int_equal(lslam_init(f, &p, &k_start, 2), LSLAM_OK);
            /* the flags' memory as it may come (lslam_init does not clear the scratch): every bit set */
            memset(f->scratch.as.shielded, 0xff, sizeof(f->scratch.as.shielded));
            memset(f->scratch.as.counted, 0xff, sizeof(f->scratch.as.counted));
            const double pose[3] = {0, 0, 0};
            const double c30 = cos(-M_PI / 6), s30 = sin(-M_PI / 6);
            const double Ap[2] = {10.0, 0.0}, Bp[2] = {10.45, 0.0}, Cp[2] = {9.55, 0.0};
            const double A2p[2] = {0.0, 12.0}, B2p[2] = {0.0, 12.45};
            const double Sp[2] = {8.0 * c30, 8.0 * s30}, Tp[2] = {8.45 * c30, 8.45 * s30}, Ip[2] = {-20.0, -10.0};
            const uint32_t U = LSLAM_ID_UNKNOWN;
            const lslam_obs_t A = obs_of(pose, Ap[0], Ap[1], U), B = obs_of(pose, Bp[0], Bp[1], U),
                              C = obs_of(pose, Cp[0], Cp[1], U), A2 = obs_of(pose, A2p[0], A2p[1], U),
                              B2 = obs_of(pose, B2p[0], B2p[1], U), S = obs_of(pose, Sp[0], Sp[1], U),
                              T = obs_of(pose, Tp[0], Tp[1], U), I = obs_of(pose, Ip[0], Ip[1], U),
                              Ssh = obs_of(pose, 7.65 * c30, 7.65 * s30, U);
            const double Dp[2] = {10.9, 0.0};
            /* A2 the pool's last record when it is deleted (D, after it, gone by then) */
            const lslam_obs_t s0[9] = {A, B, B2, S, T, I, C, A2, obs_of(pose, Dp[0], Dp[1], U)};
            assert_int_equal(lslam_control(f, 0, 0.0f, 0.0f), LSLAM_OK);
            assert_int_equal(lslam_observe(f, 0, s0, (uint16_t)(promote == 2 ? 9 : 8), NULL), LSLAM_OK);
            if (promote == 2) { /* the second sighting confirms them all but D */
                assert_int_equal(lslam_observe(f, 50000, s0, 8, NULL), LSLAM_OK);
                for (uint16_t i = 0; i < p.n_particles; i++) assert_int_equal(f->particle[i].n_tent, 1);
            }
            if (localising) f->prm.localise = 1u; /* on the map scan 0 made (as lslam_map_load would start it) */
            /* B and C against A in scan 1; A and A2 seen in scan 3; B2 against A2 from scan 4 */
            const lslam_obs_t s1[4] = {B, C, T, Ssh}, s2[3] = {B, T, Ssh}, s3[5] = {A, B, T, Ssh, A2},
                              s4[4] = {B, T, Ssh, B2};
            const lslam_obs_t *scans[8] = {s1, s2, s3, s4, s4, s4, s4, s4};
            const uint16_t counts[8] = {4, 3, 5, 4, 4, 4, 4, 4};
            /* the contradictions since the last sighting after each scan; both retired at the 6th */
            const int A_misses[5] = {1, 2, 0, 1, 2}, A2_misses[5] = {0, 0, 0, 1, 2};
            for (int s = 0; s < 8; s++) {
                const uint32_t ignored = f->cnt.ignored;
                assert_int_equal(lslam_observe(f, (s + 1) * 100000, scans[s], counts[s], NULL), LSLAM_OK);
                assert_int_equal(f->cnt.ignored - ignored, p.n_particles); /* the shielding sighting: in the band */
                for (uint16_t i = 0; i < p.n_particles; i++) {
                    const lslam_particle_t *pt = &f->particle[i];
                    tentatives_listed(pt);
                    for (uint16_t l = 0; l < pt->n_lm; l++) {
                        int found = 0;
                        for (uint16_t j = pt->grid[lslam_grid_bucket(pt->lm[l].cx, pt->lm[l].cy)]; j != LSLAM_NONE;
                             j = pt->lm[j].next)
                            found += j == l;
                        assert_int_equal(found, 1);
                    }
                    const int a = lm_at(f, pt, Ap[0], Ap[1]);
                    const int a2 = lm_at(f, pt, A2p[0], A2p[1]);
                    const double *kept[6] = {Bp, Cp, B2p, Sp, Tp, Ip}; /* S shielded; I never near a sighting */
                    for (int j = 0; j < 6; j++) assert_true(lm_at(f, pt, kept[j][0], kept[j][1]) >= 0);
                    /* D: seen at scan 0 only, tentative, aged 2 after the confirming scan, 5 at the third after it */
                    const int d = promote == 2 && s < 2;
                    assert_int_equal(lm_at(f, pt, Dp[0], Dp[1]) >= 0, d);
                    assert_int_equal(pt->n_lm, (on % 2 && s >= 5 ? 6 : 8) + d);
                    assert_int_equal(a >= 0, on % 2 == 0 || s < 5);
                    assert_int_equal(a2 >= 0, on % 2 == 0 || s < 5);
                    if (on % 2 && s < 5) {
                        assert_int_equal(pt->lm[a].misses, A_misses[s]);
                        assert_int_equal(pt->lm[a2].misses, A2_misses[s]);
                    }
                }
            }
            assert_int_equal(f->cnt.retired, on % 2 ? 2u * p.n_particles : 0u);
        }
    }
}

/* the misses in the weights (p_detect): a confirmed landmark expected in the footprint weighs its
 * particle by log(p_detect) when matched and log(1 - p_detect) when missed; one beyond the range
 * less the margin (D), one within the margin of the field of view's edge (G) and a tentative one
 * (particle 1's B, particle 0's D and G) weigh nothing. Two filters with the same seed, p_detect
 * 0.6 and 0: particle 0 (A matched, B missed in view) against particle 1 (A matched, B on
 * probation, D and G confirmed where they are not expected) differs by exactly log(0.4) more
 * with it; the particle's term is log 0.6 + log 0.4. Every variant */
static void misses_in_view_weigh_the_particle(void **state)
{
    lslam_filter_t *f = *state;
    lslam_filter_t *g = calloc(1, sizeof(*g));
    assert_non_null(g);
    for (int k = 0; k < LSLAM_FILTER_COUNT; k++) {
        float diff[2];
        for (int on = 0; on < 2; on++) {
            lslam_filter_t *h = on ? f : g;
            lslam_params_t p;
            bicycle_params(&p, (lslam_filter_kind_t)k, 2);
            p.fov_rad = 3.1415927f;
            p.known_association = 1;
            p.resample_ess_frac = 0.0f; /* the weights kept as they come */
            p.p_detect = on ? 0.6f : 0.0f;
            assert_int_equal(lslam_init(h, &p, &k_start, 2), LSLAM_OK);
            const double pose[3] = {0, 0, 0};
            const lslam_obs_t A = obs_of(pose, 10.0, 2.0, 1), B = obs_of(pose, 12.0, -5.0, 2),
                              D = obs_of(pose, 29.5, 0.5, 4),
                              G = obs_of(pose, 10.0 * cos(88.0 * M_PI / 180.0), 10.0 * sin(88.0 * M_PI / 180.0), 6);
            assert_int_equal(lslam_control(h, 0, 0.0f, 0.0f), LSLAM_OK);
            const lslam_obs_t s1[4] = {A, B, D, G};
            assert_int_equal(lslam_observe(h, 0, s1, 4, NULL), LSLAM_OK);
            const float before = h->pf.logw[0] - h->pf.logw[1];
            for (uint16_t l = 0; l < h->particle[1].n_lm; l++) {
                if (h->particle[1].lm[l].id == 2u) h->particle[1].lm[l].confirmed = 0u; /* B on probation */
            }
            for (uint16_t l = 0; l < h->particle[0].n_lm; l++) { /* D and G on probation in particle 0 only:
                                                                  * expected, they would tell them apart */
                if (h->particle[0].lm[l].id == 4u || h->particle[0].lm[l].id == 6u) h->particle[0].lm[l].confirmed = 0u;
            }
            assert_int_equal(lslam_observe(h, 100000, &A, 1, NULL), LSLAM_OK);
            diff[on] = (h->pf.logw[0] - h->pf.logw[1]) - before;
            /* the particle's own term, at this scan */
            const float want = on ? logf(0.6f) + logf(0.4f) : 0.0f;
            assert_float_equal(lslam_lm_detection(h, &h->particle[0]), want, 1e-6);
            assert_float_equal(lslam_lm_detection(h, &h->particle[1]), on ? logf(0.6f) : 0.0f, 1e-6);
        }
        assert_float_equal(diff[1] - diff[0], logf(0.4f), 1e-4);
    }
    /* p_detect in [0, 1), by name */
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 2);
    lslam_param_error_t why;
    p.p_detect = 1.0f;
    assert_int_equal(lslam_params_check(&p, &why), LSLAM_ERR_CONFIG);
    assert_string_equal(why.field, "p_detect");
    p.p_detect = -0.1f;
    assert_int_equal(lslam_params_check(&p, &why), LSLAM_ERR_CONFIG);
    p.p_detect = 0.999f;
    assert_int_equal(lslam_params_check(&p, NULL), LSLAM_OK);
    free(g);
}

/* The dense filters judge the misses where the scan's update put the particle, not where the
 * odometry had it: odometry reports 6 m ahead, the landmarks say the vehicle stood; landmark D,
 * in view from where it stands and not from 6 m ahead, is missed - and weighs its miss */
static void misses_are_judged_where_the_update_puts_the_particle(void **state)
{
    lslam_filter_t *f = *state;
    lslam_filter_t *g = calloc(1, sizeof(*g));
    assert_non_null(g);
    const lslam_filter_kind_t kinds[2] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_EXACT};
    for (int k = 0; k < 2; k++) {
        float diff[2];
        for (int on = 0; on < 2; on++) {
            lslam_filter_t *h = on ? f : g;
            lslam_params_t p;
            bicycle_params(&p, kinds[k], 2);
            p.fov_rad = 3.1415927f; /* ahead only: from 6 m on, D is behind the view's edge */
            p.known_association = 1;
            p.resample_ess_frac = 0.0f;
            p.sigma_v_mps = 8.0f; /* the odometry's 6 m within its noise: the landmarks move the vehicle back */
            p.p_detect = on ? 0.6f : 0.0f;
            assert_int_equal(lslam_init(h, &p, &k_start, 3), LSLAM_OK);
            const double pose[3] = {0, 0, 0};
            const lslam_obs_t A = obs_of(pose, 10.0, 2.0, 1), B = obs_of(pose, 12.0, -5.0, 2),
                              D = obs_of(pose, 3.0, 10.0, 4); /* bearing 73 deg here, 107 deg from (6, 0) */
            assert_int_equal(lslam_control(h, 0, 0.0f, 0.0f), LSLAM_OK);
            const lslam_obs_t s1[3] = {A, B, D};
            assert_int_equal(lslam_observe(h, 0, s1, 3, NULL), LSLAM_OK);
            for (uint16_t l = 0; l < h->particle[1].n_lm; l++) {
                if (h->particle[1].lm[l].id == 4u) h->particle[1].lm[l].confirmed = 0u; /* D counts in particle 0 only */
            }
            const float before = h->pf.logw[0] - h->pf.logw[1];
            assert_int_equal(lslam_control(h, 100000, 12.0f, 0.0f), LSLAM_OK); /* 0.5 s at 12 m/s */
            const lslam_obs_t s2[2] = {A, B};
            assert_int_equal(lslam_observe(h, 600000, s2, 2, NULL), LSLAM_OK);
            for (int i = 0; i < 2; i++) { /* the update brought it back: D in view again */
                assert_true(fabsf(h->particle[i].x[0]) < 1.5f && fabsf(h->particle[i].x[1]) < 1.5f);
            }
            diff[on] = (h->pf.logw[0] - h->pf.logw[1]) - before;
        }
        assert_float_equal(diff[1] - diff[0], logf(0.4f), 1e-4);
    }
    free(g);
}

/* A miss after a miss weighs the re-detection probability (p_redetect): B, seen at the first
 * scan, is missed in view at the second (log(1 - p_detect)) and again at the third (log(1 -
 * p_redetect)); without p_redetect both misses weigh log(1 - p_detect). Every variant */
static void a_miss_after_a_miss_weighs_the_redetection(void **state)
{
    lslam_filter_t *f = *state;
    lslam_filter_t *g = calloc(1, sizeof(*g));
    assert_non_null(g);
    for (int k = 0; k < LSLAM_FILTER_COUNT; k++) {
        for (int r = 0; r < 2; r++) { /* without and with p_redetect */
            float diff[2][2];
            for (int on = 0; on < 2; on++) {
                lslam_filter_t *h = on ? f : g;
                lslam_params_t p;
                bicycle_params(&p, (lslam_filter_kind_t)k, 2);
                p.fov_rad = 3.1415927f;
                p.known_association = 1;
                p.resample_ess_frac = 0.0f;
                p.p_detect = on ? 0.6f : 0.0f;
                p.p_redetect = on && r ? 0.25f : 0.0f;
                assert_int_equal(lslam_init(h, &p, &k_start, 2), LSLAM_OK);
                const double pose[3] = {0, 0, 0};
                const lslam_obs_t A = obs_of(pose, 10.0, 2.0, 1), B = obs_of(pose, 12.0, -5.0, 2);
                assert_int_equal(lslam_control(h, 0, 0.0f, 0.0f), LSLAM_OK);
                const lslam_obs_t s1[2] = {A, B};
                assert_int_equal(lslam_observe(h, 0, s1, 2, NULL), LSLAM_OK);
                for (uint16_t l = 0; l < h->particle[1].n_lm; l++) {
                    if (h->particle[1].lm[l].id == 2u) h->particle[1].lm[l].confirmed = 0u; /* B counts in particle 0 only */
                }
                for (int s = 0; s < 2; s++) {
                    const float before = h->pf.logw[0] - h->pf.logw[1];
                    assert_int_equal(lslam_observe(h, 100000 * (int64_t)(s + 1), &A, 1, NULL), LSLAM_OK);
                    diff[on][s] = (h->pf.logw[0] - h->pf.logw[1]) - before;
                }
            }
            assert_float_equal(diff[1][0] - diff[0][0], logf(0.4f), 1e-4);               /* after a sighting */
            assert_float_equal(diff[1][1] - diff[0][1], logf(r ? 0.75f : 0.4f), 1e-4); /* after a miss */
        }
    }
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 2);
    lslam_param_error_t why;
    p.p_redetect = 1.0f;
    assert_int_equal(lslam_params_check(&p, &why), LSLAM_ERR_CONFIG);
    assert_string_equal(why.field, "p_redetect");
    p.p_redetect = -0.1f;
    assert_int_equal(lslam_params_check(&p, &why), LSLAM_ERR_CONFIG);
    free(g);
}

/* The band's new landmarks through every planar variant's scan: A seen, then an observation
 * 1.5 m from it - past the gate, inside new_chi2 (1e4): A's band. With K = 3 and a separation of
 * 0.5 m it starts a landmark (tentative under promote_hits 3; counted in band_started, not in
 * ignored); with a separation of 2 m, or A seen K + 1 scans before, or off, it is ignored. The
 * separation is checked */
static void band_observations_start_tentative_landmarks(void **state)
{
    lslam_filter_t *f = *state;
    static const struct {
        uint8_t K;
        float sep;
        int gap, started;
    } cases[] = {{0, 0.5f, 0, 0}, {3, 0.5f, 0, 1}, {3, 0.5f, 2, 1}, {3, 0.5f, 3, 0}, {3, 2.0f, 0, 0}};
    int ran = 0;
    for (int k = 0; k < LSLAM_FILTER_COUNT; k++) {
        for (size_t c = 0; c < sizeof(cases) / sizeof(cases[0]); c++) {
            lslam_params_t p;
            bicycle_params(&p, (lslam_filter_kind_t)k, 2);
            p.new_chi2 = 1e4f;
            p.promote_hits = 3;
            p.band_new_scans = cases[c].K;
            p.band_new_sep_m = cases[c].sep;
            if (lslam_init(f, &p, &k_start, 2) != LSLAM_OK) {
                continue; /* a kind not built in */
            }
            ran++;
            const double pose[3] = {0, 0, 0};
            const lslam_obs_t A = obs_of(pose, 10.0, 2.0, LSLAM_ID_UNKNOWN), B = obs_of(pose, 10.0, 3.5, LSLAM_ID_UNKNOWN);
            assert_int_equal(lslam_control(f, 0, 0.0f, 0.0f), LSLAM_OK);
            int64_t t = 0;
            assert_int_equal(lslam_observe(f, t, &A, 1, NULL), LSLAM_OK);
            for (int g = 0; g < cases[c].gap; g++) {
                t += 100000;
                assert_int_equal(lslam_observe(f, t, NULL, 0, NULL), LSLAM_OK);
            }
            const uint32_t ignored0 = f->cnt.ignored;
            assert_int_equal(lslam_observe(f, t + 100000, &B, 1, NULL), LSLAM_OK);
            const int want = cases[c].started;
            for (uint16_t i = 0; i < p.n_particles; i++) {
                const lslam_particle_t *pt = &f->particle[i];
                assert_int_equal(pt->n_lm, want ? 2 : 1);
                if (want) {
                    assert_int_equal(pt->lm[1].confirmed, 0); /* tentative */
                    float q[2];
                    lslam_lm_pos(f, pt, 1, q);
                    assert_true(fabsf(q[1] - 3.5f) < 0.1f); /* where B was seen */
                }
            }
            assert_int_equal(f->cnt.band_started, want ? p.n_particles : 0u);
            assert_int_equal(f->cnt.ignored - ignored0, want ? 0u : p.n_particles);
        }
    }
    assert_true(ran >= 4 * 5); /* lslam, lslam-exact, FastSLAM 1.0 and 2.0 at least */
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 2);
    lslam_param_error_t why;
    p.band_new_sep_m = -0.5f;
    assert_int_equal(lslam_params_check(&p, &why), LSLAM_ERR_CONFIG);
    assert_string_equal(why.field, "band_new_sep_m");
    p.band_new_sep_m = NAN;
    assert_int_equal(lslam_params_check(&p, &why), LSLAM_ERR_CONFIG);
    p.band_new_sep_m = 0.0f;
    p.band_new_scans = 255;
    assert_int_equal(lslam_params_check(&p, &why), LSLAM_OK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(landmarks_are_filed_at_their_estimates, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(tentative_landmarks_are_confirmed_or_deleted, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(band_observations_start_tentative_landmarks, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(tentative_landmarks_expire_unconfirmed, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(a_full_tentative_list_evicts_the_oldest, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(contradicted_landmarks_are_retired, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(misses_in_view_weigh_the_particle, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(misses_are_judged_where_the_update_puts_the_particle, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(a_miss_after_a_miss_weighs_the_redetection, filter_setup, filter_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
