/* FastSLAM 2.0 really samples its pose from the observation proposal: over many seeds the pose
 * after a scan has the proposal's mean and covariance (computed here independently in double).
 * An implementation that computes the proposal and keeps its mean (a known bug of a widely
 * copied public FastSLAM 2.0) has zero spread and fails; one that samples the motion prior
 * has the prior's larger spread and fails too. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "helpers.h"
#include "internal.h"

#define RUNS 3000

static void proposal_is_sampled(void **state)
{
    (void)state;
    lslam_filter_t *f = new_filter();
    assert_non_null(f);
    double sum[3] = {0}, sum2[3][3] = {{0}};
    double prop_mean[3] = {0}, prop_cov[3][3] = {{0}}, prior_cov[3][3] = {{0}};
    for (int run = 0; run < RUNS; run++) {
        lslam_params_t p;
        bicycle_params(&p, LSLAM_FILTER_FASTSLAM2, 1);
        p.sigma_v_mps = 1.0f;
        p.sigma_steer_rad = 0.05f;
        const lslam_pose_t s = {0, 0, 0};
        assert_int_equal(lslam_init(f, &p, &s, 1000u + (uint64_t)run), LSLAM_OK);
        double pose[3] = {0, 0, 0};
        lslam_obs_t o = obs_of(pose, 10.0, 4.0, LSLAM_ID_UNKNOWN);
        assert_int_equal(lslam_control(f, 0, 2.0f, 0.0f), LSLAM_OK);
        assert_int_equal(lslam_observe(f, 0, &o, 1, NULL), LSLAM_OK); /* maps the landmark */
        assert_int_equal(lslam_control(f, 500000, 2.0f, 0.0f), LSLAM_OK);
        assert_int_equal(lslam_control(f, 1000000, 2.0f, 0.0f), LSLAM_OK); /* prior: 2 m ahead with the control noise */
        /* the scan at t = 1.5 s is taken 3 m ahead (the prior says 3 m too) */
        pose[0] = 3.0;
        o = obs_of(pose, 10.0, 4.0, LSLAM_ID_UNKNOWN);
        o.range_m += 0.05f; /* a residual so that the proposal moves the mean */
        /* advance to the scan time first to read the prior the filter will use */
        assert_int_equal(lslam_control(f, 1500000, 2.0f, 0.0f), LSLAM_OK);
        lslam_flush_motion(f); /* the pre-integrated odometry applied: read from the particle itself */
        const lslam_particle_t *pt = &f->particle[0];
        const double xp[3] = {pt->pose[0], pt->pose[1], pt->pose[2]};
        double S3[3][3] = {{pt->Ppose[0], pt->Ppose[1], pt->Ppose[2]},
                           {pt->Ppose[1], pt->Ppose[3], pt->Ppose[4]},
                           {pt->Ppose[2], pt->Ppose[4], pt->Ppose[5]}};
        const double m[2] = {pt->lm[0].m[0], pt->lm[0].m[1]};
        const double Pm[2][2] = {{pt->lm[0].P[0], pt->lm[0].P[1]}, {pt->lm[0].P[1], pt->lm[0].P[2]}};
        if (run == 0) {
            /* the proposal, in double: one EKF update of the pose Gaussian */
            const double dx = m[0] - xp[0], dy = m[1] - xp[1], q = dx * dx + dy * dy, r = sqrt(q);
            const double Hx[2][3] = {{-dx / r, -dy / r, 0}, {dy / q, -dx / q, -1}};
            const double Ht[2][2] = {{dx / r, dy / r}, {-dy / q, dx / q}};
            double S[2][2];
            for (int i = 0; i < 2; i++)
                for (int j = 0; j < 2; j++) {
                    double v = 0;
                    for (int a = 0; a < 3; a++)
                        for (int b = 0; b < 3; b++) v += Hx[i][a] * S3[a][b] * Hx[j][b];
                    for (int a = 0; a < 2; a++)
                        for (int b = 0; b < 2; b++) v += Ht[i][a] * Pm[a][b] * Ht[j][b];
                    S[i][j] = v;
                }
            S[0][0] += 0.01;
            S[1][1] += 0.0175 * 0.0175;
            const double det = S[0][0] * S[1][1] - S[0][1] * S[1][0];
            const double Si[2][2] = {{S[1][1] / det, -S[0][1] / det}, {-S[1][0] / det, S[0][0] / det}};
            double PH[3][2] = {{0}}, K[3][2] = {{0}};
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 2; j++)
                    for (int a = 0; a < 3; a++) PH[i][j] += S3[i][a] * Hx[j][a];
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 2; j++) K[i][j] = PH[i][0] * Si[0][j] + PH[i][1] * Si[1][j];
            const double y[2] = {o.range_m - r, o.bearing_rad - (atan2(dy, dx) - xp[2])};
            for (int i = 0; i < 3; i++) prop_mean[i] = xp[i] + K[i][0] * y[0] + K[i][1] * y[1];
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) {
                    prop_cov[i][j] = S3[i][j] - (K[i][0] * PH[j][0] + K[i][1] * PH[j][1]);
                    prior_cov[i][j] = S3[i][j];
                }
        }
        assert_int_equal(lslam_observe(f, 1500000, &o, 1, NULL), LSLAM_OK);
        for (int i = 0; i < 3; i++) {
            sum[i] += pt->pose[i];
            for (int j = 0; j < 3; j++) sum2[i][j] += (double)pt->pose[i] * pt->pose[j];
        }
    }
    for (int i = 0; i < 3; i++) {
        const double mean = sum[i] / RUNS;
        /* 5 standard errors of the sample mean */
        assert_true(fabs(mean - prop_mean[i]) < 5.0 * sqrt(prop_cov[i][i] / RUNS) + 1e-6);
    }
    for (int i = 0; i < 3; i++) {
        const double var = sum2[i][i] / RUNS - (sum[i] / RUNS) * (sum[i] / RUNS);
        /* the sample variance has a relative std of sqrt(2 / RUNS) = 2.6 %: allow 12 % */
        assert_true(var > 0.0);
        assert_true(fabs(var / prop_cov[i][i] - 1.0) < 0.12);
        /* and the proposal is much tighter than the prior here, so the prior would fail */
        assert_true(prop_cov[i][i] < 0.8 * prior_cov[i][i] || i == 1);
    }
    free(f);
}

/* between scans FastSLAM 2.0's pose is the Gaussian of the measured controls, the heading
 * proposal's interval model (lslam_proposal_interval step by step at the pose's own heading),
 * also across a scan that matched nothing (the Gaussian is kept, so the next interval starts from a
 * prior with heading-position covariances): the filter's pose and Ppose against the steps */
static void pose_gaussian_between_scans_is_the_interval_model(void **state)
{
    (void)state;
    lslam_filter_t *f = new_filter();
    assert_non_null(f);
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_FASTSLAM2, 1);
    p.sigma_v_mps = 0.5f;
    p.sigma_steer_rad = 0.04f;
    const lslam_pose_t s = {1.0f, -2.0f, 0.7f};
    assert_int_equal(lslam_init(f, &p, &s, 7u), LSLAM_OK);
    float pose[3] = {s.x_m, s.y_m, s.phi_rad}, P[3] = {0, 0, 0}, h[3] = {0, 0, 0};
    float held_v = 0, held_s = 0;
    for (int k = 0; k <= 40; k++) {
        const float v = 3.0f, st = k < 20 ? 0.15f : -0.08f;
        const int64_t t = (int64_t)k * 50000;
        if (k > 0) {
            float du[2], dphi;
            lslam_proposal_interval(&p, pose[2], 0.05f, held_v, held_s, P, h, du, &dphi);
            pose[0] += du[0];
            pose[1] += du[1];
            pose[2] = wrap_pi(pose[2] + dphi);
        }
        assert_int_equal(lslam_control(f, t, v, st), LSLAM_OK);
        held_v = v;
        held_s = st;
        if (k == 20) {
            assert_int_equal(lslam_observe(f, t, NULL, 0, NULL), LSLAM_OK); /* nothing seen: kept */
        }
    }
    lslam_flush_motion(f);
    const lslam_particle_t *pt = &f->particle[0];
    const float *S = pt->Ppose; /* {xx, xy, xp, yy, yp, pp} */
    const float want[6] = {P[0], P[1], h[1], P[2], h[2], h[0]};
    for (int i = 0; i < 6; i++) assert_true(fabsf(S[i] - want[i]) < 1e-4f * fabsf(want[i]) + 1e-7f);
    for (int i = 0; i < 2; i++) assert_true(fabsf(pt->pose[i] - pose[i]) < 1e-4f);
    assert_true(fabsf(wrap_pi(pt->pose[2] - pose[2])) < 1e-5f);
    print_message("  h = {%g, %g, %g}\n", (double)h[0], (double)h[1], (double)h[2]);
    /* the joint terms are there to be carried: neither zero nor equal */
    assert_true(fabsf(h[1]) > 2e-5f && fabsf(h[2]) > 2e-5f && fabsf(h[1] - h[2]) > 2e-5f);
    free(f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(proposal_is_sampled),
                                       cmocka_unit_test(pose_gaussian_between_scans_is_the_interval_model)};
    return cmocka_run_group_tests_name("fastslam2", tests, NULL, NULL);
}
