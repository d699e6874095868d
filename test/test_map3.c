/* The 6-DoF landmark table's life cycle (src/assoc3.c): retirement of contradicted landmarks, the
 * planar filters' rule (the tally shared in src/assoc.c), and the table and the dense filter left
 * consistent by each deletion - every 6-DoF variant. */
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
    const lslam_filter_kind_t kinds[4] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_EXACT, LSLAM_FILTER_FASTSLAM1,
                                          LSLAM_FILTER_FASTSLAM2};
    lslam3_filter_t *f = new_filter3();
    for (int k = 0; k < 4; k++) {
        for (int run = 0; run < 4; run++) {
            /* run 3: the bounded variant with room for 7 of the 8 in its dense filter, so that
             * A2 starts frozen and re-enters into a slot another landmark left (slot != index) */
            const int on = run == 1 || run == 3, localising = run == 2, cramped = run == 3;
            if (cramped && kinds[k] != LSLAM_FILTER_LSLAM) continue;
            lslam3_params_t p;
            lslam3_params_default(&p);
            p.kind = kinds[k];
            p.motion = LSLAM3_MOTION_RIGID;
            p.n_particles = 3;
            for (int c = 0; c < 3; c++) {
                p.sigma_v_mps[c] = 0.01f;
                p.sigma_w_rps[c] = 0.001f;
            }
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

/* retire_chi2 is checked: 0, NaN and infinity refused, by name */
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(contradicted_landmarks_are_retired),
        cmocka_unit_test(retire_chi2_is_checked),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
