/* The 6-DoF landmark table's life cycle (src/assoc3.c, src/revisit3.c): tentative landmarks and
 * their window, retirement of contradicted landmarks (the planar filters' rule, the tally shared
 * in src/assoc.c), the revisit registration, and the table and the dense filter left consistent
 * by each deletion - every 6-DoF variant. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "helpers3.h"
#include "internal3.h"
#include "lslam/filter3.h"

/* a landmark of particle i within 0.15 m of k_p0 + d: its index, else -1 */
static int lm_at(const lslam3_filter_t *f, uint16_t i, const double d[3])
{
    for (uint16_t l = 0; l < lslam3_landmark_count(f, i); l++) {
        float m[3];
        assert_int_equal(lslam3_landmark_get(f, i, l, m, NULL, NULL), LSLAM_OK);
        const double e[3] = {m[0] - k_p0[0] - d[0], m[1] - k_p0[1] - d[1], m[2] - k_p0[2] - d[2]};
        if (sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) < 0.15) return (int)l;
    }
    return -1;
}

/* the default parameters of kind with the rigid-body model, n particles and small noise (sv m/s,
 * sw rad/s on every axis) */
static void quiet_rigid(lslam3_params_t *p, lslam_filter_kind_t kind, uint16_t n, float sv, float sw)
{
    lslam3_params_default(p);
    p->kind = kind;
    p->motion = LSLAM3_MOTION_RIGID;
    p->n_particles = n;
    for (int c = 0; c < 3; c++) {
        p->sigma_v_mps[c] = sv;
        p->sigma_w_rps[c] = sw;
    }
}

/* the 6-DoF variants, each test's loop */
static const lslam_filter_kind_t k_kinds3[4] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_EXACT, LSLAM_FILTER_FASTSLAM1,
                                                LSLAM_FILTER_FASTSLAM2};
/* the revisit tests' pattern: 6 points ahead of k_p0 */
static const double k_pattern[6][3] = {{5.0, 0.3, 0.1}, {5.6, -1.1, 0.4}, {6.3, 0.9, -0.2},
                                       {4.4, 1.7, 0.5}, {7.1, -0.4, 0.8}, {5.2, -2.3, -0.6}};

/* every landmark's slot names it back, every slot is some landmark's, the state's size follows */
static void table_consistent(const lslam3_filter_t *f, uint16_t i)
{
    const lslam3_particle_t *pt = &f->particle[i];
    uint16_t with_slot = 0;
    for (uint16_t l = 0; l < pt->n_lm; l++) {
        const uint16_t s = pt->lm[l].slot;
        if (s == LSLAM_NONE) continue;
        assert_true(s < pt->n_active);
        assert_int_equal(pt->slot_lm[s], l);
        with_slot++;
    }
    assert_int_equal(with_slot, pt->n_active);
}

/* Retirement (retire_misses 3; the flags' memory full of set bits at the start, as a filter's
 * scratch may come): a landmark contradicted - a point within retire_chi2 of it went to another
 * landmark - in 3 scans since its last sighting is deleted, not in 2; a sighting starts the count
 * over; two points against it in one scan count once; an ignored point near it (the band) shields
 * it; one no point comes near (I) is never contradicted, nor is A2 while nothing is seen near it;
 * two deleted in one scan, one of them the table's last record, leave the table and the dense
 * filter consistent (the slots released: the dense variants' active set two smaller). Every
 * variant (the bounded one also with a dense filter too small for all, so that a landmark's slot
 * is not its index when it goes); retire_misses 0 deletes nothing, nor does localising on the
 * map the first scan made.
 * The vehicle stands at k_p0 with the identity rotation; the points are a stereo camera's, 0.1 m
 * deep and 0.01 m across: A 10 m ahead between B 0.6 m beyond it and C 0.6 m short of it (d^2
 * 18-24 from either's sightings, along the depth: past new_chi2 14 and certainly so by the
 * covariance's trace, so near only if the association evaluates pairs up to retire_chi2 30, not
 * cut at new_chi2), A2 / B2 the same pair 12 m to the left,
 * S / T at 8 m, 30 deg to the right, and a shielding point 0.35 m short of S (d^2 about 6:
 * ignored, in the band 4 .. 14) */
static void contradicted_landmarks_are_retired(void **state)
{
    (void)state;
    const lslam_filter_kind_t *kinds = k_kinds3;
    lslam3_filter_t *f = new_filter3();
    for (int k = 0; k < 4; k++) {
        for (int run = 0; run < 4; run++) {
            /* run 3: the bounded variant with room for 7 of the 8 in its dense filter, so that
             * A2 starts frozen and re-enters into a slot another landmark left (slot != index) */
            const int on = run == 1 || run == 3, localising = run == 2, cramped = run == 3;
            if (cramped && kinds[k] != LSLAM_FILTER_LSLAM) continue;
            lslam3_params_t p;
            quiet_rigid(&p, kinds[k], 3, 0.01f, 0.001f);
            p.gate_chi2 = 4.0f;
            p.new_chi2 = 14.0f;
            p.retire_chi2 = 30.0f;
            p.retire_misses = on || localising ? 3u : 0u;
            if (cramped) p.active_slots = 7;
            assert_int_equal(lslam3_init(f, &p, k_p0, k_R0, 5), LSLAM_OK);
            memset(f->as.shielded, 0xff, sizeof(f->as.shielded));
            memset(f->as.counted, 0xff, sizeof(f->as.counted));
            const double c30 = cos(-M_PI / 6), s30 = sin(-M_PI / 6);
            const double Ap[3] = {10.0, 0, 0}, Bp[3] = {10.6, 0, 0}, Cp[3] = {9.4, 0, 0};
            const double A2p[3] = {0, 12.0, 0}, B2p[3] = {0, 12.6, 0};
            const double Sp[3] = {8.0 * c30, 8.0 * s30, 0}, Tp[3] = {8.6 * c30, 8.6 * s30, 0};
            const double Ip[3] = {-20.0, -10.0, 0}, Shp[3] = {7.65 * c30, 7.65 * s30, 0};
            const double *where[9] = {Ap, Bp, B2p, Sp, Tp, Ip, Cp, A2p, Shp};
            lslam3_point_t P[9];
            for (int j = 0; j < 9; j++) { /* 0.1 m along the line of sight, 0.01 m across it */
                const double r = sqrt(where[j][0] * where[j][0] + where[j][1] * where[j][1]);
                const double e[3] = {where[j][0] / r, where[j][1] / r, 0};
                float Q[6];
                for (int a = 0, q = 0; a < 3; a++)
                    for (int b = a; b < 3; b++) Q[q++] = (float)((a == b ? 1e-4 : 0.0) + (0.01 - 1e-4) * e[a] * e[b]);
                P[j] = (lslam3_point_t){{(float)where[j][0], (float)where[j][1], (float)where[j][2]},
                                        {Q[0], Q[1], Q[2], Q[3], Q[4], Q[5]},
                                        LSLAM_ID_UNKNOWN};
            }
            enum { A, B, B2, S, T, I, C, A2, SH };
            const float u[6] = {0};
            assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
            /* A2 the table's last record when it is deleted */
            assert_int_equal(lslam3_observe_points(f, 0, P, 8, NULL), LSLAM_OK);
            for (uint16_t i = 0; i < p.n_particles; i++) assert_int_equal(lslam3_landmark_count(f, i), 8);
            if (localising) f->prm.localise = 1u; /* on the map scan 0 made (as lslam3_map_load starts it) */
            /* B and C against A in scan 1; A and A2 seen in scan 3; B2 against A2 from scan 4 */
            const lslam3_point_t s1[4] = {P[B], P[C], P[T], P[SH]}, s2[3] = {P[B], P[T], P[SH]},
                                 s3[5] = {P[A], P[B], P[T], P[SH], P[A2]}, s4[4] = {P[B], P[T], P[SH], P[B2]};
            const lslam3_point_t *scans[8] = {s1, s2, s3, s4, s4, s4, s4, s4};
            const uint16_t counts[8] = {4, 3, 5, 4, 4, 4, 4, 4};
            /* the contradictions since the last sighting after each scan; both retired at the 6th */
            const int A_misses[5] = {1, 2, 0, 1, 2}, A2_misses[5] = {0, 0, 0, 1, 2};
            const int dense = p.kind == LSLAM_FILTER_LSLAM || p.kind == LSLAM_FILTER_LSLAM_EXACT;
            for (int s = 0; s < 8; s++) {
                const uint32_t ignored = f->cnt.ignored;
                const int64_t t = (int64_t)(s + 1) * 100000;
                assert_int_equal(lslam3_control(f, t, u), LSLAM_OK);
                assert_int_equal(lslam3_observe_points(f, t, scans[s], counts[s], NULL), LSLAM_OK);
                assert_int_equal(f->cnt.ignored - ignored, p.n_particles); /* the shielding point: in the band */
                const int gone = on && s >= 5;
                for (uint16_t i = 0; i < p.n_particles; i++) {
                    table_consistent(f, i);
                    const int a = lm_at(f, i, Ap), a2 = lm_at(f, i, A2p);
                    const double *kept[6] = {Bp, Cp, B2p, Sp, Tp, Ip}; /* S shielded; I never near a point */
                    for (int j = 0; j < 6; j++) assert_true(lm_at(f, i, kept[j]) >= 0);
                    assert_int_equal(lslam3_landmark_count(f, i), gone ? 6 : 8);
                    if (cramped) {
                        assert_true(f->particle[i].n_active <= 7);
                        if (s == 2) assert_true(f->particle[i].lm[a2].slot != LSLAM_NONE && f->particle[i].lm[a2].slot != a2);
                    } else {
                        assert_int_equal(f->particle[i].n_active, dense ? (gone ? 6 : 8) : 0);
                    }
                    assert_int_equal(a >= 0, !gone);
                    assert_int_equal(a2 >= 0, !gone);
                    if (on && s < 5) {
                        assert_int_equal(f->particle[i].lm[a].misses, A_misses[s]);
                        assert_int_equal(f->particle[i].lm[a2].misses, A2_misses[s]);
                    }
                }
            }
            assert_int_equal(f->cnt.retired, on ? 2u * p.n_particles : 0u);
            if (on) { /* the survivors still matched where they are: B's and T's points update them */
                const uint32_t updates = f->cnt.updates + f->cnt.capped;
                assert_int_equal(lslam3_control(f, 900000, u), LSLAM_OK);
                assert_int_equal(lslam3_observe_points(f, 900000, s4, 4, NULL), LSLAM_OK);
                assert_int_equal(f->cnt.updates + f->cnt.capped - updates, 3u * p.n_particles);
                assert_int_equal(f->cnt.new_landmarks, 8u * p.n_particles);
            }
        }
    }
    free(f);
}


/* The revisit registration (revisit_min; every variant): the vehicle maps a pattern of 6
 * points, drives 1 m away and back (nothing in view), and its estimate is then moved 0.8 m (a
 * drift its covariance does not hold: white box), so the pattern's sightings start 6 young
 * copies 0.8 m off the old landmarks (with a 7th point 0.1 m from the first, new at the return).
 * (and 0.3 m up).
 * At the next scan the young ones' offset to the old is registered: their sightings go to the
 * old landmarks - each old one to one observation only (the 7th keeps its own) - the position
 * comes back to within 0.1 m of the truth and the young copies with it (one common shift), and
 * the scan after matches the old ones there. Also with the pattern's twin 0.3 m aside seen for
 * the first time at the return (young, seen one scan ago: not old, so no rival offset), and after
 * 100 scans without a landmark at the start (the history holds ids, not scan numbers). Not with
 * revisit_min 0 (the position stays 0.8 m off, the copies take the sightings), nor with an old
 * twin (two offsets with the same support: refused as ambiguous), nor with an offset beyond the
 * drift bound (revisit_drift 0: only revisit_tol_m allowed; 0.1 with 2 m travelled since the old
 * landmarks' last sighting - 3 m more before their first - allows 0.6 m), nor when fewer than revisit_min
 * agree (8 asked of 7), nor when the agreeing ones are fewer than half the young ones seen (8
 * more new points at the return, seen again with the pattern: 7 of 15), nor when the copies are
 * no longer young (revisit_young_scans 1 and a scan between; with 10, a scan between leaves them
 * young: registered). An old near-copy of the pattern
 * 0.6 m aside (the shadow: within twice the tolerance of the consensus) is no rival: registered
 * to the pattern. Not to a pattern of tentative landmarks (promote_hits 10, no window): no old
 * ones. Every variant. */
static void a_return_with_an_offset_is_registered(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    const double(*A)[3] = k_pattern;
    const lslam_filter_kind_t *kinds = k_kinds3;
    for (int k = 0; k < 4; k++) {
        for (int run = 0; run < 13; run++) {
            const int off = run == 1, twin = run == 2, tight = run == 3, few = run == 4, crowd = run == 5,
                      recent = run == 6, late = run == 7, shadow = run == 8, between = run == 9, stale = run == 10,
                      waited = run == 11, tentative = run == 12;
            const int registered = run == 0 || recent || shadow || between || waited;
            lslam3_params_t p;
            quiet_rigid(&p, kinds[k], 2, 0.005f, 0.0005f);
            p.sampled_association = 0;
            p.revisit_min = (uint8_t)(off ? 0 : few ? 8 : 4);
            p.revisit_old_scans = 5;
            p.revisit_young_scans = (uint16_t)(late ? 1 : 10);
            p.revisit_drift = tight ? 0.0f : stale ? 0.1f : 1.0f;
            p.promote_hits = (uint8_t)(tentative ? 10 : 1); /* the pattern's 3 sightings leave it tentative */
            p.promote_scans = 0;
            assert_int_equal(lslam3_init(f, &p, k_p0, k_R0, 9), LSLAM_OK);
            /* 0..5 the pattern, 6 the point beside its first, 7..12 its twin 1.5 m to the left
             * (the shadow: 0.6 m), 13..20 the crowd */
            lslam3_point_t P[21];
            for (int j = 0; j < 21; j++) {
                double a[3];
                if (j < 6 || (j >= 7 && j < 13)) {
                    memcpy(a, A[j < 6 ? j : j - 7], sizeof(a));
                    a[1] += j >= 7 ? (shadow ? 0.6 : recent ? 0.3 : 1.5) : 0.0;
                } else if (j == 6) {
                    a[0] = A[0][0] + 0.1, a[1] = A[0][1], a[2] = A[0][2];
                } else {
                    a[0] = 9.0 + 0.7 * (j - 13), a[1] = -3.0 + 1.1 * (j - 13), a[2] = 1.0;
                }
                P[j] = (lslam3_point_t){{(float)a[0], (float)a[1], (float)a[2]}, {4e-4f, 0, 0, 4e-4f, 0, 4e-4f},
                                        LSLAM_ID_UNKNOWN};
            }
            lslam3_point_t first[12], ret[21];
            uint16_t n1 = 0, nr = 0;
            for (int j = 0; j < 6; j++) first[n1++] = P[j];
            for (int j = 7; j < 13 && (twin || shadow); j++) first[n1++] = P[j];
            for (int j = 0; j < 7; j++) ret[nr++] = P[j];
            for (int j = 7; j < 13 && recent; j++) ret[nr++] = P[j];
            for (int j = 13; j < 21 && crowd; j++) ret[nr++] = P[j];
            int64_t t = 0;
            const float still[6] = {0}, away[6] = {1.0f, 0, 0, 0, 0, 0}, back[6] = {-1.0f, 0, 0, 0, 0, 0};
            for (int s = 0; s < 100 && waited; s++, t += 100000) /* scans without a landmark: their number grows, the ids do not */
                assert_int_equal(lslam3_observe_points(f, t, NULL, 0, NULL), LSLAM_OK);
            if (stale) { /* 3 m driven before the pattern is first seen: not travelled since its sighting */
                assert_int_equal(lslam3_control(f, t, away), LSLAM_OK);
                for (int s = 0; s < 15; s++, t += 100000) assert_int_equal(lslam3_observe_points(f, t, NULL, 0, NULL), LSLAM_OK);
                assert_int_equal(lslam3_control(f, t, back), LSLAM_OK);
                for (int s = 0; s < 15; s++, t += 100000) assert_int_equal(lslam3_observe_points(f, t, NULL, 0, NULL), LSLAM_OK);
            }
            assert_int_equal(lslam3_control(f, t, still), LSLAM_OK);
            for (int s = 0; s < 3; s++, t += 100000) assert_int_equal(lslam3_observe_points(f, t, first, n1, NULL), LSLAM_OK);
            assert_int_equal(lslam3_control(f, t, away), LSLAM_OK);
            for (int s = 0; s < 10; s++, t += 100000) assert_int_equal(lslam3_observe_points(f, t, NULL, 0, NULL), LSLAM_OK);
            assert_int_equal(lslam3_control(f, t, back), LSLAM_OK);
            for (int s = 0; s < 10; s++, t += 100000) assert_int_equal(lslam3_observe_points(f, t, NULL, 0, NULL), LSLAM_OK);
            assert_int_equal(lslam3_control(f, t, still), LSLAM_OK);
            for (uint16_t i = 0; i < p.n_particles; i++) {
                assert_float_equal(f->particle[i].x[0], k_p0[0], 0.05); /* back where it started */
                f->particle[i].x[0] += 0.8f; /* the drift */
                f->particle[i].x[2] += 0.3f;
            }
            /* the return, seen from the true pose: every sighting a young landmark */
            assert_int_equal(lslam3_observe_points(f, t, ret, nr, NULL), LSLAM_OK);
            t += 100000;
            for (uint16_t i = 0; i < p.n_particles; i++) assert_int_equal(lslam3_landmark_count(f, i), n1 + nr);
            if (late || between) { /* a scan between: the copies still young at the next (not when late) */
                assert_int_equal(lslam3_observe_points(f, t, NULL, 0, NULL), LSLAM_OK);
                t += 100000;
            }
            /* the registration's scan: the pattern and the point beside it (and the crowd) */
            const uint32_t updates = f->cnt.updates;
            const uint16_t ns = crowd ? nr : 7;
            assert_int_equal(lslam3_observe_points(f, t, ret, ns, NULL), LSLAM_OK);
            t += 100000;
            assert_int_equal(f->cnt.updates - updates, (uint32_t)ns * p.n_particles); /* every sighting matched */
            for (uint16_t a = 0; a < ns; a++) /* (the last particle's association) one landmark each */
                for (uint16_t b = 0; b < a; b++) assert_int_not_equal(f->as.match[a], f->as.match[b]);
            assert_int_equal(f->cnt.revisits, registered ? p.n_particles : 0u);
            assert_int_equal(f->cnt.revisit_refused, twin ? p.n_particles : 0u);
            for (uint16_t i = 0; i < p.n_particles; i++) {
                const lslam3_particle_t *pt = &f->particle[i];
                table_consistent(f, i);
                const double e = fabs(pt->x[0] - k_p0[0]), ez = fabs(pt->x[2] - k_p0[2]);
                if (registered) {
                    assert_true(e < 0.1 && ez < 0.1);
                } else {
                    assert_true(e > 0.7 && ez > 0.25);
                }
                /* the old landmarks (the first 6) seen in this scan only when registered */
                for (uint16_t l = 0; l < 6; l++) assert_int_equal(pt->lm[l].last_seen == f->scan, registered);
                /* the young copies: moved with the position when registered, else where they began */
                for (uint16_t l = n1; l < n1 + 6; l++) {
                    float m[3];
                    assert_int_equal(lslam3_landmark_get(f, i, l, m, NULL, NULL), LSLAM_OK);
                    const double dx = m[0] - (k_p0[0] + A[l - n1][0]);
                    if (registered) {
                        assert_true(fabs(dx) < 0.15);
                    } else {
                        assert_true(fabs(dx - 0.8) < 0.1);
                        assert_int_equal(pt->lm[l].last_seen, f->scan);
                    }
                }
            }
            /* and on: the next scan matches the old landmarks at the corrected position */
            if (registered) {
                assert_int_equal(lslam3_observe_points(f, t, ret, 6, NULL), LSLAM_OK);
                for (uint16_t i = 0; i < p.n_particles; i++) {
                    for (uint16_t l = 0; l < 6; l++) assert_int_equal(f->particle[i].lm[l].last_seen, f->scan);
                    assert_true(fabs(f->particle[i].x[0] - k_p0[0]) < 0.1);
                }
            }
        }
    }
    free(f);
}

/* The registration's shift and weight, every variant: two particles drifted apart (0.8 / 0.6 m
 * along x, 0.3 m up) both register at the return, seeing 5 of the pattern's 6 points. The particle is weighed for the offset t by log N(t; 0, |t|^2 / 3 I)
 * (-1.5 log(2 pi |t|^2 / 3) - 1.5), so after the scan the particle with the smaller offset leads
 * by 1.5 ln(|t0|^2 / |t1|^2) in log weight, t ~ the drift (no resampling). The young copy of the
 * unseen sixth point moves by the offset: in FastSLAM 1.0 exactly as the (sampled, not updated)
 * position does; and a FastSLAM record (unseen: its own EKF, no update) gets the shift's variance
 * revisit_tol_m^2 / 3 on its diagonal exactly, its covariance else unchanged. */
static void the_registration_shifts_and_weighs(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    const double(*A)[3] = k_pattern;
    const lslam_filter_kind_t *kinds = k_kinds3;
    const float drift[2][3] = {{0.8f, 0.0f, 0.3f}, {0.6f, 0.0f, 0.3f}};
    for (int k = 0; k < 4; k++) {
        lslam3_params_t p;
        quiet_rigid(&p, kinds[k], 2, 0.005f, 0.0005f);
        p.sampled_association = 0;
        p.revisit_min = 4;
        p.revisit_old_scans = 5;
        p.revisit_young_scans = 10;
        p.revisit_drift = 1.0f;
        p.resample_ess_frac = 0.0f;
        assert_int_equal(lslam3_init(f, &p, k_p0, k_R0, 9), LSLAM_OK);
        lslam3_point_t P[6];
        for (int j = 0; j < 6; j++) {
            P[j] = (lslam3_point_t){{(float)A[j][0], (float)A[j][1], (float)A[j][2]},
                                    {4e-4f, 0, 0, 4e-4f, 0, 4e-4f},
                                    LSLAM_ID_UNKNOWN};
        }
        int64_t t = 0;
        const float still[6] = {0}, away[6] = {1.0f, 0, 0, 0, 0, 0}, back[6] = {-1.0f, 0, 0, 0, 0, 0};
        assert_int_equal(lslam3_control(f, t, still), LSLAM_OK);
        for (int s = 0; s < 3; s++, t += 100000) assert_int_equal(lslam3_observe_points(f, t, P, 6, NULL), LSLAM_OK);
        assert_int_equal(lslam3_control(f, t, away), LSLAM_OK);
        for (int s = 0; s < 10; s++, t += 100000) assert_int_equal(lslam3_observe_points(f, t, NULL, 0, NULL), LSLAM_OK);
        assert_int_equal(lslam3_control(f, t, back), LSLAM_OK);
        for (int s = 0; s < 10; s++, t += 100000) assert_int_equal(lslam3_observe_points(f, t, NULL, 0, NULL), LSLAM_OK);
        assert_int_equal(lslam3_control(f, t, still), LSLAM_OK);
        for (uint16_t i = 0; i < 2; i++) {
            for (int c = 0; c < 3; c++) f->particle[i].x[c] += drift[i][c];
        }
        assert_int_equal(lslam3_observe_points(f, t, P, 6, NULL), LSLAM_OK); /* the young copies */
        t += 100000;
        float x0[2][3], m0[2][3], P0[2][6];
        for (uint16_t i = 0; i < 2; i++) {
            assert_int_equal(lslam3_landmark_count(f, i), 12);
            memcpy(x0[i], f->particle[i].x, sizeof(x0[i]));
            assert_int_equal(lslam3_landmark_get(f, i, 6 + 5, m0[i], P0[i], NULL), LSLAM_OK);
        }
        const float lw0[2] = {f->pf.logw[0], f->pf.logw[1]};
        assert_int_equal(lslam3_observe_points(f, t, P, 5, NULL), LSLAM_OK);
        assert_int_equal(f->cnt.revisits, 2u);
        assert_int_equal(f->cnt.resamples, 0u);
        const double d0 = (double)(drift[0][0] * drift[0][0] + drift[0][2] * drift[0][2]);
        const double d1 = (double)(drift[1][0] * drift[1][0] + drift[1][2] * drift[1][2]);
        const double lead = (double)((f->pf.logw[1] - lw0[1]) - (f->pf.logw[0] - lw0[0]));
        assert_float_equal(lead, 1.5 * log(d0 / d1), 0.15);
        const float r2 = p.revisit_tol_m * p.revisit_tol_m / 3.0f;
        for (uint16_t i = 0; i < 2; i++) {
            float m[3], Pm[6];
            assert_int_equal(lslam3_landmark_get(f, i, 6 + 5, m, Pm, NULL), LSLAM_OK);
            for (int c = 0; c < 3; c++) {
                assert_float_equal(m[c] - m0[i][c], -drift[i][c], 0.05); /* moved with the offset */
                if (kinds[k] == LSLAM_FILTER_FASTSLAM1) {
                    assert_float_equal(m[c] - m0[i][c], f->particle[i].x[c] - x0[i][c], 2e-3); /* and the motion's draw */
                }
            }
            if (kinds[k] == LSLAM_FILTER_FASTSLAM1 || kinds[k] == LSLAM_FILTER_FASTSLAM2) {
                for (int q = 0; q < 6; q++) {
                    const int diag = q == 0 || q == 3 || q == 5;
                    assert_float_equal(Pm[q], P0[i][q] + (diag ? r2 : 0.0f), 1e-6);
                }
            }
        }
    }
    free(f);
}

/* Tentative landmarks (promote_hits 3, promote_scans 5), every variant: the vehicle stands at
 * k_p0; A is seen in scans 1, 2, 3 (confirmed at its third sighting: counted once, kept through
 * 10 more scans), B once in scan 1 (a false detection: deleted after scan 5, its fifth, not in
 * its fourth), C in scans 1 and 2 (its window runs from its first sighting: deleted after scan
 * 5 too, a second sighting does not restart it); a deletion leaves the table and the dense
 * filter consistent. With promote_scans 0 the unconfirmed ones stay; with promote_hits 1 (the
 * default) every landmark is confirmed at once and none deleted. A tentative landmark is no old
 * one to the revisit registration and never retired (not near-paired): with retire_misses 1, a
 * tentative D beside which a point starts a landmark in the next scan is not retired, a
 * confirmed one would be; promoted, its contradictions count from 0 (not from its age). */
static void tentative_landmarks_are_confirmed_or_deleted(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    const lslam_filter_kind_t *kinds = k_kinds3;
    const double pos[3][3] = {{5.0, 0.3, 0.1}, {5.6, -1.1, 0.4}, {6.3, 0.9, -0.2}};
    for (int k = 0; k < 4; k++) {
        for (int run = 0; run < 3; run++) {
            const int never = run == 1, at_once = run == 2;
            lslam3_params_t p;
            quiet_rigid(&p, kinds[k], 2, 0.005f, 0.0005f);
            p.sampled_association = 0;
            p.promote_hits = (uint8_t)(at_once ? 1 : 3);
            p.promote_scans = (uint8_t)(never ? 0 : 5);
            assert_int_equal(lslam3_init(f, &p, k_p0, k_R0, 9), LSLAM_OK);
            lslam3_point_t P[3];
            for (int j = 0; j < 3; j++) {
                P[j] = (lslam3_point_t){{(float)pos[j][0], (float)pos[j][1], (float)pos[j][2]},
                                        {4e-4f, 0, 0, 4e-4f, 0, 4e-4f},
                                        LSLAM_ID_UNKNOWN};
            }
            const float still[6] = {0};
            int64_t t = 0;
            assert_int_equal(lslam3_control(f, t, still), LSLAM_OK);
            const lslam3_point_t s1[3] = {P[0], P[1], P[2]}, s2[2] = {P[0], P[2]};
            for (int s = 1; s <= 15; s++, t += 100000) {
                const lslam3_point_t *pts = s == 1 ? s1 : s <= 3 ? s2 : NULL;
                const uint16_t n = (uint16_t)(s == 1 ? 3 : s == 2 ? 2 : s == 3 ? 1 : 0);
                assert_int_equal(lslam3_observe_points(f, t, pts, n, NULL), LSLAM_OK);
                for (uint16_t i = 0; i < p.n_particles; i++) {
                    table_consistent(f, i);
                    const int a = lm_at(f, i, pos[0]), b = lm_at(f, i, pos[1]), c = lm_at(f, i, pos[2]);
                    assert_true(a >= 0); /* A: tentative, then confirmed */
                    const int gone = !never && !at_once && s >= 5;
                    assert_int_equal(b < 0, gone);
                    assert_int_equal(c < 0, gone);
                    if (!at_once) {
                        assert_int_equal(lslam3_lm_confirmed(f, &f->particle[i].lm[a]), s >= 3);
                    }
                }
                assert_int_equal(f->cnt.promoted, at_once ? 0u : s >= 3 ? p.n_particles : 0u);
                assert_int_equal(f->cnt.deleted, (!never && !at_once && s >= 5) ? 2u * p.n_particles : 0u);
            }
        }
        /* a tentative landmark is never retired: D seen once, then a point 0.133 m above it
         * (d^2 about 22: past new_chi2 14.16, within retire_chi2 30) starts another - which
         * contradicts D when D is confirmed (retire_misses 1: deleted), not when tentative */
        for (int conf = 0; conf < 2; conf++) {
            lslam3_params_t p;
            quiet_rigid(&p, kinds[k], 2, 0.005f, 0.0005f);
            p.sampled_association = 0;
            p.promote_hits = (uint8_t)(conf ? 1 : 3);
            p.retire_misses = 1;
            assert_int_equal(lslam3_init(f, &p, k_p0, k_R0, 9), LSLAM_OK);
            const lslam3_point_t D = {{5.0f, 0.3f, 0.1f}, {4e-4f, 0, 0, 4e-4f, 0, 4e-4f}, LSLAM_ID_UNKNOWN};
            const lslam3_point_t E = {{5.0f, 0.3f, 0.233f}, {4e-4f, 0, 0, 4e-4f, 0, 4e-4f}, LSLAM_ID_UNKNOWN};
            const float still[6] = {0};
            assert_int_equal(lslam3_control(f, 0, still), LSLAM_OK);
            assert_int_equal(lslam3_observe_points(f, 0, &D, 1, NULL), LSLAM_OK);
            assert_int_equal(lslam3_observe_points(f, 100000, &E, 1, NULL), LSLAM_OK);
            for (uint16_t i = 0; i < p.n_particles; i++) {
                assert_int_equal(lslam3_landmark_count(f, i), conf ? 1 : 2);
                float m[3];
                assert_int_equal(lslam3_landmark_get(f, i, conf ? 0 : 1, m, NULL, NULL), LSLAM_OK);
                assert_float_equal(m[2], k_p0[2] + 0.233, 0.03); /* E's: the one kept when D goes */
            }
            assert_int_equal(f->cnt.retired, conf ? p.n_particles : 0u);
        }
        /* promoted, a landmark's contradictions start at 0 (not at its scans as a tentative one):
         * D seen in scans 1-3 (confirmed at 3, two scans old), then E 0.115 m above it (d^2 about
         * 25 to D seen thrice) in scans 4, 5, 6 - with retire_misses 3, D goes after the third
         * contradiction, not the first */
        {
            lslam3_params_t p;
            quiet_rigid(&p, kinds[k], 2, 0.005f, 0.0005f);
            p.sampled_association = 0;
            p.promote_hits = 3;
            p.retire_misses = 3;
            assert_int_equal(lslam3_init(f, &p, k_p0, k_R0, 9), LSLAM_OK);
            const lslam3_point_t D = {{5.0f, 0.3f, 0.1f}, {4e-4f, 0, 0, 4e-4f, 0, 4e-4f}, LSLAM_ID_UNKNOWN};
            const lslam3_point_t E = {{5.0f, 0.3f, 0.215f}, {4e-4f, 0, 0, 4e-4f, 0, 4e-4f}, LSLAM_ID_UNKNOWN};
            const float still[6] = {0};
            assert_int_equal(lslam3_control(f, 0, still), LSLAM_OK);
            for (int s = 1; s <= 6; s++) {
                assert_int_equal(lslam3_observe_points(f, 100000 * (int64_t)s, s <= 3 ? &D : &E, 1, NULL), LSLAM_OK);
                assert_int_equal(f->cnt.promoted, (s >= 6 ? 2u : s >= 3 ? 1u : 0u) * p.n_particles); /* E too, at its third */
                assert_int_equal(f->cnt.retired, s >= 6 ? p.n_particles : 0u);
            }
        }
    }
    free(f);
}

/* a tentative landmark expected in the sensor's view and missed there delete_misses scans in a
 * row is deleted (the planar filters' rule, by the particle's own pose): A, in the view, goes at
 * its third miss; B (beside it in azimuth), C (beyond the range), F (above it in elevation) and
 * E (inside the view, but nearer its edge than the margin) are never expected and stay; D, seen
 * every third scan, is missed twice in a row at most - its misses start over at each sighting -
 * and is confirmed at its third sighting. Every variant; without the view refused by name */
static void a_tentative_landmark_missed_in_view_is_deleted(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    /* body-frame points; the vehicle at k_p0 heading along world X (k_R0), then turned 90 deg
     * about Z (the view read in the body frame, not the world's) */
    enum { A, B, C, D, E, F, NPT };
    const double pos[NPT][3] = {{5.0, 0.3, 0.1}, {2.0, 3.0, 0.0}, {12.0, 0.0, 0.0},
                                {4.0, -0.5, 0.2}, {5.0, 4.8, 0.0}, {5.0, 0.0, 5.5}};
    const float yaw90[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
    lslam3_point_t P[NPT];
    for (int j = 0; j < NPT; j++) {
        P[j] = (lslam3_point_t){{(float)pos[j][0], (float)pos[j][1], (float)pos[j][2]},
                                {4e-4f, 0, 0, 4e-4f, 0, 4e-4f},
                                LSLAM_ID_UNKNOWN};
    }
    for (int turned = 0; turned < 2; turned++) {
        const float *R0 = turned ? yaw90 : k_R0;
        double w[NPT][3]; /* the world offsets from k_p0: R0 pos */
        for (int j = 0; j < NPT; j++) {
            for (int r = 0; r < 3; r++) {
                w[j][r] = R0[3 * r] * pos[j][0] + R0[3 * r + 1] * pos[j][1] + R0[3 * r + 2] * pos[j][2];
            }
        }
        for (int k = 0; k < 4; k++) {
            lslam3_params_t p;
            quiet_rigid(&p, k_kinds3[k], 2, 0.005f, 0.0005f);
            p.sampled_association = 0;
            p.promote_hits = 3;
            p.promote_scans = 0; /* the window never deletes: only the misses do */
            p.delete_misses = 3;
            p.view_range_m = 10.0f;
            p.view_az_rad = p.view_el_rad = 0.5f * LSLAM_PI; /* +-45 deg */
            p.view_margin_m = 0.3f;
            assert_int_equal(lslam3_init(f, &p, k_p0, R0, 9), LSLAM_OK);
            const float still[6] = {0};
            assert_int_equal(lslam3_control(f, 0, still), LSLAM_OK);
            for (int s = 1; s <= 8; s++) {
                const int d_seen = s % 3 == 1; /* scans 1, 4, 7 */
                const uint16_t n = s == 1 ? (uint16_t)NPT : (uint16_t)d_seen;
                assert_int_equal(lslam3_observe_points(f, 100000 * (int64_t)s, s == 1 ? P : &P[D], n, NULL), LSLAM_OK);
                for (uint16_t i = 0; i < p.n_particles; i++) {
                    table_consistent(f, i);
                    assert_int_equal(lm_at(f, i, w[A]) < 0, s >= 4);
                    assert_true(lm_at(f, i, w[B]) >= 0 && lm_at(f, i, w[C]) >= 0 && lm_at(f, i, w[E]) >= 0 &&
                                lm_at(f, i, w[F]) >= 0);
                    const int d = lm_at(f, i, w[D]);
                    assert_true(d >= 0);
                    assert_int_equal(lslam3_lm_confirmed(f, &f->particle[i].lm[d]), s >= 7);
                }
                assert_int_equal(f->cnt.deleted, s >= 4 ? p.n_particles : 0u);
            }
            /* the evidence needs the view */
            p.view_range_m = 0.0f;
            lslam_param_error_t why;
            assert_int_equal(lslam3_params_check(&p, &why), LSLAM_ERR_CONFIG);
            assert_string_equal(why.field, "view_range_m");
            p.delete_misses = 0;
            assert_int_equal(lslam3_params_check(&p, NULL), LSLAM_OK);
        }
    }
    free(f);
}

/* points at pos (the vehicle's frame), 2 cm each axis, unknown ids */
static void points_at(const double pos[][3], int n, lslam3_point_t *P)
{
    for (int j = 0; j < n; j++) {
        P[j] = (lslam3_point_t){{(float)pos[j][0], (float)pos[j][1], (float)pos[j][2]},
                                {4e-4f, 0, 0, 4e-4f, 0, 4e-4f},
                                LSLAM_ID_UNKNOWN};
    }
}

/* the view's tests' filter: two particles of kind, the view 10 m deep and 90 x 90 deg about the
 * centre direction (yaw, pitch), the weights kept as they come, promote_hits K (no window),
 * delete_misses, p_detect and p_redetect; started still */
static void view_filter(lslam3_filter_t *f, lslam_filter_kind_t kind, uint8_t promote, uint8_t del, float pd, float pr,
                        float yaw, float pitch)
{
    lslam3_params_t p;
    quiet_rigid(&p, kind, 2, 0.005f, 0.0005f);
    p.sampled_association = 0;
    p.resample_ess_frac = 0.0f;
    p.promote_hits = promote;
    p.promote_scans = 0;
    p.delete_misses = del;
    p.view_range_m = 10.0f;
    p.view_az_rad = p.view_el_rad = 0.5f * LSLAM_PI;
    p.view_yaw_rad = yaw;
    p.view_pitch_rad = pitch;
    p.p_detect = pd;
    p.p_redetect = pr;
    assert_int_equal(lslam3_init(f, &p, k_p0, k_R0, 9), LSLAM_OK);
    const float still[6] = {0};
    assert_int_equal(lslam3_control(f, 0, still), LSLAM_OK);
}

/* the misses' tests' filter: the view along body X, no deletion */
static void misses_filter(lslam3_filter_t *f, lslam_filter_kind_t kind, uint8_t promote, float pd, float pr)
{
    view_filter(f, kind, promote, 0, pd, pr, 0.0f, 0.0f);
}

/* the misses in the weights in 6-DoF (p_detect, with the view): as the planar test - particle 0
 * (A matched, B missed in view, C on probation) against particle 1 (B on probation, C confirmed
 * beyond the view's range): with p_detect 0.6 the two differ by exactly log 0.4 more than
 * without; needs the view */
static void misses_in_view_weigh_the_particle(void **state)
{
    (void)state;
    lslam3_filter_t *fs[2] = {new_filter3(), new_filter3()};
    const double pos[3][3] = {{5.0, 0.3, 0.1}, {4.0, -0.5, 0.2}, {12.0, 0.0, 0.0}}; /* A, B, C */
    lslam3_point_t P[3];
    points_at(pos, 3, P);
    for (int k = 0; k < 4; k++) {
        float diff[2];
        for (int on = 0; on < 2; on++) {
            lslam3_filter_t *f = fs[on];
            misses_filter(f, k_kinds3[k], 2, on ? 0.6f : 0.0f, 0.0f);
            for (int s = 1; s <= 2; s++) { /* all three seen twice: confirmed */
                assert_int_equal(lslam3_observe_points(f, 100000 * (int64_t)s, P, 3, NULL), LSLAM_OK);
            }
            const float before = f->pf.logw[0] - f->pf.logw[1];
            const int b1 = lm_at(f, 1, pos[1]);
            assert_true(b1 >= 0 && lslam3_lm_confirmed(f, &f->particle[1].lm[b1]));
            f->particle[1].lm[b1].hits = 1; /* B on probation in particle 1 */
            const int c0 = lm_at(f, 0, pos[2]);
            assert_true(c0 >= 0);
            f->particle[0].lm[c0].hits = 1; /* C on probation in particle 0: expected, it would tell them apart */
            assert_int_equal(lslam3_observe_points(f, 300000, P, 1, NULL), LSLAM_OK);
            diff[on] = (f->pf.logw[0] - f->pf.logw[1]) - before;
        }
        assert_float_equal(diff[1] - diff[0], logf(0.4f), 1e-4);
    }
    /* in [0, 1), and only with the view */
    lslam3_params_t p;
    quiet_rigid(&p, LSLAM_FILTER_LSLAM, 2, 0.005f, 0.0005f);
    lslam_param_error_t why;
    p.p_detect = 0.5f;
    assert_int_equal(lslam3_params_check(&p, &why), LSLAM_ERR_CONFIG);
    assert_string_equal(why.field, "view_range_m");
    p.view_range_m = 5.0f;
    assert_int_equal(lslam3_params_check(&p, NULL), LSLAM_OK);
    p.p_detect = 1.0f;
    assert_int_equal(lslam3_params_check(&p, &why), LSLAM_ERR_CONFIG);
    assert_string_equal(why.field, "p_detect");
    free(fs[0]);
    free(fs[1]);
}

/* A landmark the scan starts weighs nothing of the detection model, even confirmed at once
 * (promote 1): its sighting is the new landmark's p0, not a match's p_D. D is moved out of the
 * view in particle 0's map, so that its next sighting starts a new one there and matches in
 * particle 1 - whose match alone weighs log p_D */
static void a_new_landmark_weighs_no_detection(void **state)
{
    (void)state;
    lslam3_filter_t *fs[2] = {new_filter3(), new_filter3()};
    const double pos[3][3] = {{5.0, 0.3, 0.1}, {4.0, -0.5, 0.2}, {6.0, 1.0, 0.2}}; /* A, B, D */
    lslam3_point_t P[3];
    points_at(pos, 3, P);
    for (int k = 0; k < 4; k++) {
        float diff[2];
        for (int on = 0; on < 2; on++) {
            lslam3_filter_t *f = fs[on];
            misses_filter(f, k_kinds3[k], 1, on ? 0.6f : 0.0f, 0.0f);
            assert_int_equal(lslam3_observe_points(f, 100000, P, 3, NULL), LSLAM_OK);
            const int d0 = lm_at(f, 0, pos[2]);
            assert_true(d0 >= 0);
            lslam3_landmark_t *lm = &f->particle[0].lm[d0];
            float *m = lm->slot != LSLAM_NONE ? &f->particle[0].x[lslam3_slot_index(lm->slot)] : lm->m;
            m[0] += 50.0f; /* particle 0's D far beyond the view's range */
            const uint16_t n0 = lslam3_landmark_count(f, 0);
            const float before = f->pf.logw[0] - f->pf.logw[1];
            assert_int_equal(lslam3_observe_points(f, 200000, &P[2], 1, NULL), LSLAM_OK); /* D alone */
            assert_int_equal(lslam3_landmark_count(f, 0), n0 + 1u); /* a new one in particle 0 */
            assert_int_equal(lslam3_landmark_count(f, 1), n0);      /* matched in particle 1 */
            diff[on] = (f->pf.logw[0] - f->pf.logw[1]) - before;
        }
        /* A and B missed in view in both; D a match in particle 1 only */
        assert_float_equal(diff[1] - diff[0], -logf(0.6f), 1e-4);
    }
    free(fs[0]);
    free(fs[1]);
}

/* The view looks along its centre direction (view_yaw_rad about body Z, then view_pitch_rad
 * towards +Z), for both uses of the view: a tentative landmark missed in it is deleted
 * (delete_misses), a confirmed one missed in it weighs log(1 - p_detect); out of it, neither.
 * A point behind (a camera looking backwards: yaw pi or -pi), to the left, above, behind and
 * above (yaw pi, then pitch up: the order of the two turns), and on either side of a view
 * turned 45 deg (the turn a rotation: the side it turns to); every variant */
static void the_view_looks_along_its_centre_direction(void **state)
{
    (void)state;
    const float pi = LSLAM_PI;
    const struct {
        double pos[3];
        float yaw, pitch;
        int in;
    } cases[] = {
        {{5.0, 0.3, 0.1}, 0.0f, 0.0f, 1},          {{-5.0, 0.3, 0.1}, 0.0f, 0.0f, 0},
        {{-5.0, 0.3, 0.1}, pi, 0.0f, 1},           {{-5.0, 0.3, 0.1}, -pi, 0.0f, 1},
        {{-5.0, 0.3, 0.1}, 0.5f * pi, 0.0f, 0},    {{0.3, 5.0, 0.1}, 0.5f * pi, 0.0f, 1},
        {{0.3, 5.0, 0.1}, -0.5f * pi, 0.0f, 0},    {{0.3, 0.2, 5.0}, 0.0f, 0.5f * pi, 1},
        {{0.3, 0.2, 5.0}, 0.0f, -0.5f * pi, 0},    {{0.3, 0.2, 5.0}, 0.0f, 0.0f, 0},
        {{-3.5, 0.1, 3.5}, pi, 0.25f * pi, 1},     {{-3.5, 0.1, 3.5}, pi, -0.25f * pi, 0},
        {{-3.5, 0.1, 3.5}, 0.0f, 0.25f * pi, 0},   {{3.5, 0.1, -3.5}, 0.0f, -0.25f * pi, 1},
        {{3.0, 3.0, 0.1}, 0.25f * pi, 0.0f, 1},    {{3.0, -3.0, 0.1}, 0.25f * pi, 0.0f, 0},
    };
    lslam3_filter_t *fs[2] = {new_filter3(), new_filter3()};
    for (int k = 0; k < 4; k++) {
        for (size_t c = 0; c < sizeof(cases) / sizeof(cases[0]); c++) {
            lslam3_point_t P;
            points_at(&cases[c].pos, 1, &P);
            /* a tentative landmark, missed twice */
            lslam3_filter_t *f = fs[0];
            view_filter(f, k_kinds3[k], 3, 2, 0.0f, 0.0f, cases[c].yaw, cases[c].pitch);
            assert_int_equal(lslam3_observe_points(f, 100000, &P, 1, NULL), LSLAM_OK);
            for (int s = 2; s <= 3; s++) {
                assert_int_equal(lslam3_observe_points(f, 100000 * (int64_t)s, NULL, 0, NULL), LSLAM_OK);
            }
            for (uint16_t i = 0; i < 2; i++) {
                assert_int_equal(lm_at(f, i, cases[c].pos) < 0, cases[c].in);
            }
            assert_int_equal(f->cnt.deleted, cases[c].in ? 2u : 0u);
            /* a confirmed landmark (particle 0) missed once, against one on probation (particle 1) */
            float diff[2];
            for (int on = 0; on < 2; on++) {
                f = fs[on];
                view_filter(f, k_kinds3[k], 2, 0, on ? 0.6f : 0.0f, 0.0f, cases[c].yaw, cases[c].pitch);
                for (int s = 1; s <= 2; s++) {
                    assert_int_equal(lslam3_observe_points(f, 100000 * (int64_t)s, &P, 1, NULL), LSLAM_OK);
                }
                const int l1 = lm_at(f, 1, cases[c].pos);
                assert_true(l1 >= 0);
                f->particle[1].lm[l1].hits = 1;
                const float before = f->pf.logw[0] - f->pf.logw[1];
                assert_int_equal(lslam3_observe_points(f, 300000, NULL, 0, NULL), LSLAM_OK);
                diff[on] = (f->pf.logw[0] - f->pf.logw[1]) - before;
            }
            assert_float_equal(diff[1] - diff[0], cases[c].in ? logf(0.4f) : 0.0f, 1e-4);
        }
    }
    /* the direction's ranges: yaw [-pi, pi], pitch [-pi/2, pi/2] */
    lslam3_params_t p;
    quiet_rigid(&p, LSLAM_FILTER_LSLAM, 2, 0.005f, 0.0005f);
    lslam_param_error_t why;
    p.view_yaw_rad = -pi;
    p.view_pitch_rad = 0.5f * pi;
    assert_int_equal(lslam3_params_check(&p, NULL), LSLAM_OK);
    p.view_yaw_rad = 3.2f;
    assert_int_equal(lslam3_params_check(&p, &why), LSLAM_ERR_CONFIG);
    assert_string_equal(why.field, "view_yaw_rad");
    p.view_yaw_rad = 0.0f;
    p.view_pitch_rad = -1.6f;
    assert_int_equal(lslam3_params_check(&p, &why), LSLAM_ERR_CONFIG);
    assert_string_equal(why.field, "view_pitch_rad");
    free(fs[0]);
    free(fs[1]);
}

/* A miss after a miss weighs the re-detection probability, as the planar filters' (p_redetect):
 * B, seen at the second scan, missed in view at the third (log(1 - p_detect)) and again at the
 * fourth (log(1 - p_redetect)); every variant */
static void a_miss_after_a_miss_weighs_the_redetection(void **state)
{
    (void)state;
    lslam3_filter_t *fs[2] = {new_filter3(), new_filter3()};
    const double pos[2][3] = {{5.0, 0.3, 0.1}, {4.0, -0.5, 0.2}}; /* A, B */
    lslam3_point_t P[2];
    points_at(pos, 2, P);
    for (int k = 0; k < 4; k++) {
        float diff[2][2];
        for (int on = 0; on < 2; on++) {
            lslam3_filter_t *f = fs[on];
            misses_filter(f, k_kinds3[k], 2, on ? 0.6f : 0.0f, on ? 0.25f : 0.0f);
            for (int s = 1; s <= 2; s++) { /* both seen twice: confirmed */
                assert_int_equal(lslam3_observe_points(f, 100000 * (int64_t)s, P, 2, NULL), LSLAM_OK);
            }
            const int b1 = lm_at(f, 1, pos[1]);
            assert_true(b1 >= 0);
            f->particle[1].lm[b1].hits = 1; /* B on probation in particle 1: counts in particle 0 only */
            for (int s = 0; s < 2; s++) { /* A alone, twice */
                const float before = f->pf.logw[0] - f->pf.logw[1];
                assert_int_equal(lslam3_observe_points(f, 300000 + 100000 * (int64_t)s, P, 1, NULL), LSLAM_OK);
                diff[on][s] = (f->pf.logw[0] - f->pf.logw[1]) - before;
            }
        }
        assert_float_equal(diff[1][0] - diff[0][0], logf(0.4f), 1e-4);  /* after a sighting */
        assert_float_equal(diff[1][1] - diff[0][1], logf(0.75f), 1e-4); /* after a miss */
    }
    lslam3_params_t p;
    quiet_rigid(&p, LSLAM_FILTER_LSLAM, 2, 0.005f, 0.0005f);
    p.view_range_m = 5.0f;
    p.p_detect = 0.5f;
    p.p_redetect = 1.0f;
    lslam_param_error_t why;
    assert_int_equal(lslam3_params_check(&p, &why), LSLAM_ERR_CONFIG);
    assert_string_equal(why.field, "p_redetect");
    free(fs[0]);
    free(fs[1]);
}

/* retire_chi2 is checked: 0, NaN and infinity refused, by name */
/* The band's new landmarks in 6-DoF (the planar filters' rule, shared in src/assoc.c): A seen at
 * the first scan, then `gap` empty scans, then a point 0.3 m above it - far past the gate, inside
 * new_chi2 (1e4): in A's band. It starts a landmark when A was seen within the last K scans (gap
 * K - 1) and lies at least the separation from it (0.2 m), else it is ignored (K = 0: off; gap K:
 * stale; separation 0.4 m: too near). Every variant: L-SLAM's A in the dense state, FastSLAM's in
 * its record; the robot away from the origin (k_p0), so the point is placed from it */
static void band_points_beside_a_fresh_landmark_start_one(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    static const struct {
        uint8_t K;
        float sep;
        int gap, started;
    } cases[] = {{0, 0.2f, 0, 0}, {3, 0.2f, 2, 1}, {3, 0.2f, 3, 0}, {3, 0.4f, 0, 0}, {1, 0.0f, 0, 1}};
    for (int k = 0; k < 4; k++) {
        for (size_t c = 0; c < sizeof(cases) / sizeof(cases[0]); c++) {
            lslam3_params_t p;
            quiet_rigid(&p, k_kinds3[k], 2, 0.005f, 0.0005f);
            p.sampled_association = 0;
            p.new_chi2 = 1e4f;
            p.band_new_scans = cases[c].K;
            p.band_new_sep_m = cases[c].sep;
            assert_int_equal(lslam3_init(f, &p, k_p0, k_R0, 9), LSLAM_OK);
            const lslam3_point_t A = {{5.0f, 0.3f, 0.1f}, {4e-4f, 0, 0, 4e-4f, 0, 4e-4f}, LSLAM_ID_UNKNOWN};
            const lslam3_point_t B = {{5.0f, 0.3f, 0.4f}, {4e-4f, 0, 0, 4e-4f, 0, 4e-4f}, LSLAM_ID_UNKNOWN};
            const float still[6] = {0};
            int64_t t = 0;
            assert_int_equal(lslam3_control(f, t, still), LSLAM_OK);
            assert_int_equal(lslam3_observe_points(f, t, &A, 1, NULL), LSLAM_OK);
            for (int g = 0; g < cases[c].gap; g++) {
                t += 100000;
                assert_int_equal(lslam3_observe_points(f, t, NULL, 0, NULL), LSLAM_OK);
            }
            const uint32_t ignored0 = f->cnt.ignored;
            assert_int_equal(lslam3_observe_points(f, t + 100000, &B, 1, NULL), LSLAM_OK);
            const int want = cases[c].started;
            for (uint16_t i = 0; i < p.n_particles; i++) {
                table_consistent(f, i);
                assert_int_equal(lslam3_landmark_count(f, i), want ? 2 : 1);
                assert_int_equal(f->as.decision[0], want ? LSLAM_DEC_NEW : LSLAM_DEC_IGNORE);
            }
            assert_int_equal(f->cnt.band_started, want ? p.n_particles : 0u);
            assert_int_equal(f->cnt.ignored - ignored0, want ? 0u : p.n_particles);
        }
    }
    /* the separation is checked: negative or NaN refused by name */
    lslam3_params_t p;
    quiet_rigid(&p, LSLAM_FILTER_LSLAM, 2, 0.005f, 0.0005f);
    lslam_param_error_t why;
    p.band_new_sep_m = -0.1f;
    assert_int_equal(lslam3_params_check(&p, &why), LSLAM_ERR_CONFIG);
    assert_string_equal(why.field, "band_new_sep_m");
    p.band_new_sep_m = NAN;
    assert_int_equal(lslam3_params_check(&p, &why), LSLAM_ERR_CONFIG);
    p.band_new_sep_m = 0.0f;
    assert_int_equal(lslam3_params_check(&p, &why), LSLAM_OK);
    free(f);
}

static void retire_chi2_is_checked(void **state)
{
    (void)state;
    const float bad[3] = {0.0f, NAN, INFINITY};
    for (int j = 0; j < 3; j++) {
        lslam3_params_t p;
        lslam3_params_default(&p);
        p.retire_chi2 = bad[j];
        lslam_param_error_t why;
        assert_int_equal(lslam3_params_check(&p, &why), LSLAM_ERR_CONFIG);
        assert_string_equal(why.field, "retire_chi2");
    }
    lslam3_params_t p;
    lslam3_params_default(&p);
    assert_int_equal(p.retire_misses, 0);
    lslam_param_error_t why;
    assert_int_equal(lslam3_params_check(&p, &why), LSLAM_OK);
}

/* the revisit registration's parameters are checked, by name: the radius, the tolerance > 0, the
 * windows at least 1 (the young one below the history's LSLAM3_REVISIT_RING), the drift >= 0;
 * off by default; and promote_hits at least 1 */
static void revisit_parameters_are_checked(void **state)
{
    (void)state;
    lslam3_params_t d;
    lslam3_params_default(&d);
    assert_int_equal(d.revisit_min, 0);
    lslam_param_error_t why;
    assert_int_equal(lslam3_params_check(&d, &why), LSLAM_OK);
    for (int j = 0; j < 8; j++) {
        lslam3_params_t p = d;
        const char *name = NULL;
        switch (j) {
        case 0: p.revisit_radius_m = 0.0f, name = "revisit_radius_m"; break;
        case 1: p.revisit_tol_m = NAN, name = "revisit_tol_m"; break;
        case 2: p.revisit_old_scans = 0, name = "revisit_old_scans"; break;
        case 3: p.revisit_young_scans = 0, name = "revisit_young_scans"; break;
        case 4: p.revisit_young_scans = LSLAM3_REVISIT_RING, name = "revisit_young_scans"; break;
        case 5: p.revisit_drift = -0.01f, name = "revisit_drift"; break;
        case 6: p.revisit_drift = INFINITY, name = "revisit_drift"; break;
        default: p.revisit_tol_m = 0.0f, name = "revisit_tol_m"; break;
        }
        assert_int_equal(lslam3_params_check(&p, &why), LSLAM_ERR_CONFIG);
        assert_string_equal(why.field, name);
    }
    /* the tentative landmarks': promote_hits at least 1 (off: 1, the default), the window 40 */
    assert_int_equal(d.promote_hits, 1);
    assert_int_equal(d.promote_scans, 40);
    lslam3_params_t q = d;
    q.promote_hits = 0;
    assert_int_equal(lslam3_params_check(&q, &why), LSLAM_ERR_CONFIG);
    assert_string_equal(why.field, "promote_hits");
    lslam3_params_t p = d;
    p.revisit_young_scans = LSLAM3_REVISIT_RING - 1;
    p.revisit_drift = 0.0f;
    assert_int_equal(lslam3_params_check(&p, &why), LSLAM_OK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(contradicted_landmarks_are_retired),
        cmocka_unit_test(retire_chi2_is_checked),
        cmocka_unit_test(band_points_beside_a_fresh_landmark_start_one),
        cmocka_unit_test(a_return_with_an_offset_is_registered),
        cmocka_unit_test(the_registration_shifts_and_weighs),
        cmocka_unit_test(tentative_landmarks_are_confirmed_or_deleted),
        cmocka_unit_test(a_tentative_landmark_missed_in_view_is_deleted),
        cmocka_unit_test(misses_in_view_weigh_the_particle),
        cmocka_unit_test(a_new_landmark_weighs_no_detection),
        cmocka_unit_test(a_miss_after_a_miss_weighs_the_redetection),
        cmocka_unit_test(the_view_looks_along_its_centre_direction),
        cmocka_unit_test(revisit_parameters_are_checked),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
