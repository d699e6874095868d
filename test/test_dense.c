/* The planar L-SLAM's dense filter (src/dense.c): its active set (a landmark unseen for
 * active_window scans frozen) and its sampled association (the association drawn at a position
 * drawn from the particle's Gaussian, the heading deviation conditioned on it), against closed
 * forms computed here in double. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "helpers.h"
#include "internal.h"

static const lslam_pose_t k_start = {0.0f, 0.0f, 0.0f};

/* lslam freezes a landmark unseen for active_window scans: seen at scan 1, window 3, still
 * active after scan 3, frozen at scan 4 */
static void the_active_window_freezes_after_w_scans(void **state)
{
    lslam_filter_t *f = *state;
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 1);
    p.active_window = 3;
    p.active_slots = 8;
    assert_int_equal(lslam_init(f, &p, &k_start, 1), LSLAM_OK);
    const double pose[3] = {0, 0, 0};
    lslam_obs_t both[2] = {obs_of(pose, 10.0, 5.0, LSLAM_ID_UNKNOWN), obs_of(pose, 12.0, -6.0, LSLAM_ID_UNKNOWN)};
    assert_int_equal(lslam_control(f, 0, 0.0f, 0.0f), LSLAM_OK);
    assert_int_equal(lslam_observe(f, 0, both, 2, NULL), LSLAM_OK); /* scan 1: both */
    for (int scan = 2; scan <= 4; scan++) {
        assert_int_equal(lslam_observe(f, scan * 100000, &both[1], 1, NULL), LSLAM_OK); /* the second only */
        lslam_landmark_est_t e;
        assert_int_equal(lslam_landmark_count(f, 0), 2);
        assert_int_equal(lslam_landmark_get(f, 0, 0, &e), LSLAM_OK);
        assert_int_equal(e.active, scan < 4 ? 1 : 0);
        assert_int_equal(lslam_landmark_get(f, 0, 1, &e), LSLAM_OK);
        assert_int_equal(e.active, 1);
    }
    assert_int_equal(f->cnt.frozen, 1);
}

/* the particles (of 100, seeds 1..10) choosing landmark A after one sighting between two
 * landmarks A (10.5, 0) and B (9.5, 0), 0.4 m from A and 0.6 m from B, the robot's position
 * uncertain by 0.5 m (wheel slip, the heading known). mode 0: A and B in the dense filter, mapped
 * from the known start; 1: the same frozen (independent of the robot); 2: mapped after a quarter
 * second of slip (correlated with the robot), then frozen */
static int planar_choosing_a(lslam_filter_t *f, uint8_t sampled, uint8_t known, int mode, double *sd_x)
{
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 100);
    p.sigma_v_mps = 0.0f;
    p.sigma_steer_rad = 0.0f;
    p.sigma_range_m = 0.005f;
    p.sigma_bearing_rad = 0.0005f;
    p.slip_m2ps = 0.25f;
    p.heading_proposal = 0;
    p.resample_ess_frac = 0.0f;
    p.known_association = known;
    p.sampled_association = sampled;
    p.active_window = mode != 0 ? 1u : 20u;
    const double pose[3] = {0, 0, 0};
    const int64_t t_map = mode == 2 ? 250000 : 0;
    int a = 0;
    for (int seed = 1; seed <= 10; seed++) {
        assert_int_equal(lslam_init(f, &p, &k_start, (uint64_t)seed), LSLAM_OK);
        assert_int_equal(lslam_control(f, 0, 0.0f, 0.0f), LSLAM_OK);
        assert_int_equal(lslam_control(f, t_map, 0.0f, 0.0f), LSLAM_OK);
        lslam_obs_t ab[2] = {obs_of(pose, 10.5, 0.0, 1u), obs_of(pose, 9.5, 0.0, 2u)};
        assert_int_equal(lslam_observe(f, t_map, ab, 2, NULL), LSLAM_OK);
        if (mode != 0) {
            /* a scan of somewhere else: A and B, unseen for one, are frozen after it */
            lslam_obs_t far = obs_of(pose, -5.0, 8.0, 3u);
            assert_int_equal(lslam_control(f, 500000, 0.0f, 0.0f), LSLAM_OK);
            assert_int_equal(lslam_observe(f, 500000, &far, 1, NULL), LSLAM_OK);
            assert_int_equal(f->particle[0].lm[0].slot, LSLAM_NONE);
        }
        assert_int_equal(lslam_control(f, 1000000, 0.0f, 0.0f), LSLAM_OK);
        *sd_x = sqrt((double)f->particle[0].P[0]);
        lslam_obs_t z = obs_of(pose, 10.1, 0.0, 2u); /* marker B's id */
        assert_int_equal(lslam_observe(f, 1000000, &z, 1, NULL), LSLAM_OK);
        for (uint16_t i = 0; i < p.n_particles; i++) {
            const lslam_landmark_t *l = f->particle[i].lm;
            assert_true(f->particle[i].n_lm >= 2 && l[0].last_seen != l[1].last_seen);
            a += l[0].last_seen > l[1].last_seen;
        }
    }
    return a;
}

/* Sampled association in the planar filter, as in 6-DoF (test_filter3): at the mean every
 * particle takes the likelier A; ranked at a position drawn from its filter, a particle takes A
 * when its draw lies on A's side of the midpoint, P = Phi(0.1 / sd_x), within 4 binomial sd of
 * 1000, dense and frozen from the known start; frozen with the correlation dropped, ranked at the
 * marginal (A for all); known association unaffected (B for all) */
static void sampled_association_tries_both_landmarks(void **state)
{
    lslam_filter_t *f = *state;
    for (int mode = 0; mode <= 2; mode++) {
        double sd;
        assert_int_equal(planar_choosing_a(f, 0, 0, mode, &sd), 1000);
        const int a = planar_choosing_a(f, 1, 0, mode, &sd);
        ASSERT_SAMPLED_SHARE(a, mode, sd);
        assert_int_equal(planar_choosing_a(f, 1, 1, mode, &sd), 0);
    }
}

/* log N(y; 0, S) in double, S packed {xx, xy, yy} */
static double ll2_d(const double S[3], double y0, double y1)
{
    const double det = S[0] * S[2] - S[1] * S[1];
    const double d2 = (S[2] * y0 * y0 - 2.0 * S[1] * y0 * y1 + S[0] * y1 * y1) / det;
    return -0.5 * d2 - 0.5 * log(det) - log(2.0 * M_PI);
}

/* the share of draws dp ~ N(0, Ppp) for which candidate A's likelihood given the draw is above
 * B's (double, M draws of the test's own generator), from the measurement model z = theta - p -
 * J eta + v alone: theta independent of p (frozen from the known start), (p, eta) jointly
 * Gaussian with Cov(p, eta) = h = (h1, h2), Var(eta) = h0, so that given p = mean + dp, eta is
 * N(h^T Pi dp, h0 - h^T Pi h) (Pi = Ppp^-1) and z is N(m - mean - dp - J E[eta | p], Pl +
 * Var(eta | p) J J^T + Q): candidate X's innovation y + dp + J E[eta | p]. cross 1: that; 0:
 * eta taken as independent of p (E = 0, Var = h0); -1: the correlation with the wrong sign */
static double share_a_given_draws(const double Ppp[3], const double h[3], const double J[2], const double Q[3],
                                  const double Pl[2][3], const double y[2][2], int cross)
{
    const double det = Ppp[0] * Ppp[2] - Ppp[1] * Ppp[1];
    const double Pi[3] = {Ppp[2] / det, -Ppp[1] / det, Ppp[0] / det};
    const double g[2] = {Pi[0] * h[1] + Pi[1] * h[2], Pi[1] * h[1] + Pi[2] * h[2]}; /* Pi h */
    const double var = cross != 0 ? h[0] - (h[1] * g[0] + h[2] * g[1]) : h[0];
    double S[2][3];
    for (int x = 0; x < 2; x++) {
        S[x][0] = Pl[x][0] + Q[0] + var * J[0] * J[0];
        S[x][1] = Pl[x][1] + Q[1] + var * J[0] * J[1];
        S[x][2] = Pl[x][2] + Q[2] + var * J[1] * J[1];
    }
    const double l00 = sqrt(Ppp[0]), l10 = Ppp[1] / l00, l11 = sqrt(Ppp[2] - l10 * l10);
    lslam_rng_t r;
    lslam_rng_seed(&r, 77);
    enum { M = 200000 };
    int a = 0;
    for (int t = 0; t < M; t++) {
        const double g0 = lslam_rng_normal(&r), g1 = lslam_rng_normal(&r);
        const double dp[2] = {l00 * g0, l10 * g0 + l11 * g1};
        const double eta = (double)cross * (g[0] * dp[0] + g[1] * dp[1]); /* E[eta | p] */
        const double sh[2] = {dp[0] + J[0] * eta, dp[1] + J[1] * eta};
        a += ll2_d(S[0], y[0][0] + sh[0], y[0][1] + sh[1]) > ll2_d(S[1], y[1][0] + sh[0], y[1][1] + sh[1]);
    }
    return (double)a / M;
}

/* Sampled association with the heading proposal: the observation's deviation term -J eta is
 * correlated with the drawn position (Cov(-J eta, p) = -J h^T), and the likelihood given the draw
 * conditions it too. Two landmarks A and B mapped from the known start and frozen (independent
 * of the robot); the robot driven 0.9 s at 3 m/s with a noisy steering (its heading deviation and
 * the position it moves correlated, along y) and a little slip; then a point seen between them,
 * B the likelier at the mean: ahead (A (12, 0.75), B (12, -0.25), the point (12, 0): J along y,
 * the correlation's direction) and to the side (A (x + 0.6, 9), B (x - 0.2, 9), the point (x, 9)
 * at the robot's x: J along x, across it, where a transposed Cov(-J eta, p) would differ); both
 * candidates within the gate of their marginal, Var(theta - p - J eta) (checked).
 * The share of 1000 particles (10 seeds, each particle alike before the scan - checked) taking A
 * is the double oracle's, from the particle's own Ppp, h, and the landmarks' marginals, within 4
 * binomial sd; the oracles without the correlation and (ahead) with its sign flipped are out of
 * that reach (the test tells them) */
static void sampled_association_conditions_the_heading_deviation(void **state)
{
    lslam_filter_t *f = *state;
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 100);
    p.sigma_v_mps = 0.0f;
    p.sigma_steer_rad = 0.15f;
    p.sigma_range_m = 0.005f;
    p.sigma_bearing_rad = 0.0005f;
    p.slip_m2ps = 0.0005f;
    p.heading_proposal = 1;
    p.sampled_association = 1;
    p.resample_ess_frac = 0.0f;
    p.active_window = 1u;
    const double start[3] = {0, 0, 0};
    const double xe = 2.7; /* where the robot ends, 0.9 s at 3 m/s */
    for (int side = 0; side <= 1; side++) {
        const double A[2] = {side ? xe + 0.6 : 12.0, side ? 9.0 : 0.75};
        const double B[2] = {side ? xe - 0.2 : 12.0, side ? 9.0 : -0.25};
        int a = 0;
        double want = 0.0, without = 0.0, flipped = 0.0, Ppp1[3] = {0}, h1[3] = {0};
        for (int seed = 1; seed <= 10; seed++) {
            assert_int_equal(lslam_init(f, &p, &k_start, (uint64_t)seed), LSLAM_OK);
            assert_int_equal(lslam_control(f, 0, 0.0f, 0.0f), LSLAM_OK);
            lslam_obs_t ab[2] = {obs_of(start, A[0], A[1], LSLAM_ID_UNKNOWN), obs_of(start, B[0], B[1], LSLAM_ID_UNKNOWN)};
            assert_int_equal(lslam_observe(f, 0, ab, 2, NULL), LSLAM_OK);
            lslam_obs_t far = obs_of(start, -5.0, -8.0, LSLAM_ID_UNKNOWN); /* A and B frozen after it */
            assert_int_equal(lslam_observe(f, 0, &far, 1, NULL), LSLAM_OK);
            assert_int_equal(f->particle[0].lm[0].slot, LSLAM_NONE);
            assert_int_equal(f->particle[0].lm[1].slot, LSLAM_NONE);
            for (int k = 1; k <= 10; k++) assert_int_equal(lslam_control(f, 100000 * k, 3.0f, 0.0f), LSLAM_OK);
            lslam_flush_motion(f); /* the interval applied: the state the association sees */
            const lslam_particle_t *pt = &f->particle[0];
            const uint16_t st = f->dense_stride;
            const double pose[3] = {pt->pose[0], pt->pose[1], pt->pose[2]};
            assert_true(fabs(pose[0] - xe) < 1e-3 && fabs(pose[1]) < 1e-6 && fabs(pose[2]) < 1e-6);
            lslam_obs_t z = obs_of(pose, side ? pose[0] : 12.0, side ? 9.0 : 0.0, LSLAM_ID_UNKNOWN);
            const double Ppp[3] = {pt->P[packed_index(st, 0, 0)], pt->P[packed_index(st, 0, 1)],
                                   pt->P[packed_index(st, 1, 1)]};
            const double h[3] = {pt->hp[0], pt->hp[1], pt->hp[2]};
            for (uint16_t i = 1; i < p.n_particles; i++) /* the particles alike before the scan */
                assert_true(f->particle[i].hp[2] == pt->hp[2] && f->particle[i].P[packed_index(st, 1, 1)] == (float)Ppp[2]);
            if (seed == 1) {
                /* the oracle from particle 0 of seed 1 (the heading is not sampled between
                 * scans, the slip is in the filter: every seed starts the scan alike - checked) */
                memcpy(Ppp1, Ppp, sizeof(Ppp1));
                memcpy(h1, h, sizeof(h1));
                float zr[2], Qf[3];
                lslam_rb_to_rel(z.range_m, z.bearing_rad, pt->pose[2], p.sigma_range_m, p.sigma_bearing_rad, zr, Qf);
                const double J[2] = {-zr[1], zr[0]}, Q[3] = {Qf[0], Qf[1], Qf[2]};
                double Pl[2][3], y[2][2];
                for (int x = 0; x < 2; x++) {
                    const lslam_landmark_t *l = &pt->lm[x];
                    for (int q = 0; q < 3; q++) Pl[x][q] = l->P[q];
                    y[x][0] = zr[0] - (l->m[0] - pt->x[0]);
                    y[x][1] = zr[1] - (l->m[1] - pt->x[1]);
                    assert_true(l->Pdep[0] == 0.0f && l->Pdep[1] == 0.0f && l->Pdep[2] == 0.0f); /* independent */
                    /* the marginal: Pl + Ppp + h0 J J^T + h J^T + J h^T + Q; within the gate */
                    const double Sm[3] = {Pl[x][0] + Ppp[0] + h[0] * J[0] * J[0] + 2.0 * h[1] * J[0] + Q[0],
                                          Pl[x][1] + Ppp[1] + h[0] * J[0] * J[1] + h[1] * J[1] + h[2] * J[0] + Q[1],
                                          Pl[x][2] + Ppp[2] + h[0] * J[1] * J[1] + 2.0 * h[2] * J[1] + Q[2]};
                    const double dm = Sm[0] * Sm[2] - Sm[1] * Sm[1];
                    const double d2 = (Sm[2] * y[x][0] * y[x][0] - 2.0 * Sm[1] * y[x][0] * y[x][1] + Sm[0] * y[x][1] * y[x][1]) / dm;
                    assert_true(d2 < 0.9 * p.gate_chi2);
                }
                want = share_a_given_draws(Ppp, h, J, Q, Pl, (const double (*)[2])y, 1);
                without = share_a_given_draws(Ppp, h, J, Q, Pl, (const double (*)[2])y, 0);
                flipped = share_a_given_draws(Ppp, h, J, Q, Pl, (const double (*)[2])y, -1);
                print_message("  %s: position sd %.3f / %.3f m, heading sd %.4f rad, corr(p_y, eta) %.2f\n",
                              side ? "to the side" : "ahead", sqrt(Ppp[0]), sqrt(Ppp[2]), sqrt(h[0]),
                              h[2] / sqrt(h[0] * Ppp[2]));
            } else {
                assert_memory_equal(Ppp, Ppp1, sizeof(Ppp));
                assert_memory_equal(h, h1, sizeof(h));
            }
            assert_int_equal(lslam_observe(f, 1000000, &z, 1, NULL), LSLAM_OK);
            for (uint16_t i = 0; i < p.n_particles; i++) {
                const lslam_landmark_t *l = f->particle[i].lm;
                assert_true(l[0].last_seen != l[1].last_seen);
                a += l[0].last_seen > l[1].last_seen;
            }
        }
        /* the test tells the correlation from none (both geometries) and from its sign flipped
         * (ahead: to the side, dp_x and dp_y independent, the sign does not change the spread) */
        ASSERT_ORACLE_SHARE(a, want, without, flipped, !side);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(the_active_window_freezes_after_w_scans, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(sampled_association_tries_both_landmarks, filter_setup, filter_teardown),
        cmocka_unit_test_setup_teardown(sampled_association_conditions_the_heading_deviation, filter_setup,
                                        filter_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
