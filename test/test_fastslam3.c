/* The 6-DoF FastSLAM 1.0 and 2.0 (src/fastslam3.c): the drawn translation, the landmark EKFs as
 * the linear posterior, FastSLAM 2.0's proposal drawing from its posterior and weighing each match
 * once, its pose Gaussian checked and cleared by an aided rotation, the azimuth wrapped. */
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
#include "internal3.h"

/* FastSLAM 2.0 weighs a particle by its proposal's predictive density, once: the landmark EKF
 * updated after the draw adds nothing to the weight. Two particles at the known start (no motion,
 * so the pose Gaussian is 0 and the predictive density is N(y; 0, R^T P R + Q) exactly), one
 * landmark each, the second's mean moved: their log weights differ by the two densities' logs */
static void fastslam2_weighs_each_match_once(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.kind = LSLAM_FILTER_FASTSLAM2;
    prm.n_particles = 2;
    prm.known_association = 1;
    prm.resample_ess_frac = 0.0f; /* the weights kept */
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
    lslam3_point_t pt = {{2.0f, 0.5f, -0.3f}, {0.02f, 0.004f, 0.0f, 0.03f, 0.0f, 0.01f}, 9u};
    assert_int_equal(lslam3_observe_points(f, 0, &pt, 1, NULL), LSLAM_OK); /* mapped at p0 + z */
    f->particle[1].lm[0].m[0] += 0.4f;
    f->particle[1].lm[0].m[2] -= 0.2f;
    pt.z[0] += 0.05f; /* the second sighting, a little off */
    double ll[2];
    for (int i = 0; i < 2; i++) {
        float m[3], P[6];
        assert_int_equal(lslam3_landmark_get(f, (uint16_t)i, 0, m, P, NULL), LSLAM_OK);
        const double S[6] = {(double)P[0] + pt.Q[0], (double)P[1] + pt.Q[1], (double)P[2] + pt.Q[2],
                             (double)P[3] + pt.Q[3], (double)P[4] + pt.Q[4], (double)P[5] + pt.Q[5]};
        const double y[3] = {pt.z[0] - (m[0] - k_p0[0]), pt.z[1] - (m[1] - k_p0[1]), pt.z[2] - (m[2] - k_p0[2])};
        /* S^-1 by cofactors (R = I) */
        const double a = S[0], b = S[1], c = S[2], d = S[3], e = S[4], g = S[5];
        const double det = a * (d * g - e * e) - b * (b * g - e * c) + c * (b * e - d * c);
        const double I[6] = {(d * g - e * e) / det, (c * e - b * g) / det, (b * e - c * d) / det,
                             (a * g - c * c) / det, (b * c - a * e) / det, (a * d - b * b) / det};
        const double q = y[0] * (I[0] * y[0] + I[1] * y[1] + I[2] * y[2]) +
                         y[1] * (I[1] * y[0] + I[3] * y[1] + I[4] * y[2]) +
                         y[2] * (I[2] * y[0] + I[4] * y[1] + I[5] * y[2]);
        ll[i] = -0.5 * (q + log(det) + 3.0 * log(6.283185307179586));
    }
    assert_int_equal(lslam3_observe_points(f, 0, &pt, 1, NULL), LSLAM_OK);
    const double got = (double)lslam3_log_weight(f, 1) - (double)lslam3_log_weight(f, 0);
    print_message("  log weight difference %.4f, the predictive densities' %.4f\n", got, ll[1] - ll[0]);
    assert_true(fabs(ll[1] - ll[0]) > 1.0); /* the check can see a double count */
    assert_true(fabs(got - (ll[1] - ll[0])) < 1e-3 * fabs(ll[1] - ll[0]) + 1e-3);
    free(f);
}

/* the rotation given (aiding) takes the whole rotation out of FastSLAM 2.0's pose Gaussian: its
 * rotation block and its cross terms with the position, not only the latter */
static void an_aided_rotation_clears_the_pose_gaussians_rotation(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.kind = LSLAM_FILTER_FASTSLAM2;
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.n_particles = 1;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
    const float u[6] = {1.0f, 0.2f, 0.0f, 0.1f, 0.0f, 0.2f};
    for (int k = 0; k < 5; k++) {
        assert_int_equal(lslam3_control(f, (int64_t)k * 100000, u), LSLAM_OK);
    }
    const lslam3_particle_t *pt = &f->particle[0];
    assert_true(pt->P[6 * 4 + 4] > 0.0f && pt->P[6 * 0 + 4] != 0.0f); /* a rotation variance, a cross term */
    const float Rg[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    assert_int_equal(lslam3_control_aided(f, 500000, u, Rg), LSLAM_OK);
    for (int a = 0; a < 6; a++) {
        for (int b = 3; b < 6; b++) {
            assert_true(pt->P[6 * a + b] == 0.0f && pt->P[6 * b + a] == 0.0f);
        }
    }
    assert_true(pt->P[0] > 0.0f); /* the position's own block kept */
    free(f);
}

/* the landmark EKFs' azimuth innovation is wrapped: a landmark straight behind, mapped at azimuth
 * pi - 0.01 and seen again at -pi + 0.01 (0.02 rad away, not 6.26), barely moves */
static void fastslam_azimuth_innovation_is_wrapped(void **state)
{
    (void)state;
    const lslam_filter_kind_t kinds[2] = {LSLAM_FILTER_FASTSLAM1, LSLAM_FILTER_FASTSLAM2};
    for (int v = 0; v < 2; v++) {
        lslam3_filter_t *f = new_filter3();
        lslam3_params_t prm;
        lslam3_params_default(&prm);
        prm.kind = kinds[v];
        prm.n_particles = 1;
        prm.known_association = 1;
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
        lslam3_obs_t o = {3.0f, 3.1315927f, 0.1f, 4u};
        assert_int_equal(lslam3_observe(f, 0, &o, 1, NULL), LSLAM_OK);
        float m0[3], m1[3];
        assert_int_equal(lslam3_landmark_get(f, 0, 0, m0, NULL, NULL), LSLAM_OK);
        o.az_rad = -3.1315927f;
        assert_int_equal(lslam3_observe(f, 0, &o, 1, NULL), LSLAM_OK);
        assert_int_equal(lslam3_landmark_get(f, 0, 0, m1, NULL, NULL), LSLAM_OK);
        const double d = sqrt((double)(m1[0] - m0[0]) * (m1[0] - m0[0]) + (double)(m1[1] - m0[1]) * (m1[1] - m0[1]) +
                              (double)(m1[2] - m0[2]) * (m1[2] - m0[2]));
        assert_true(d < 0.05); /* half the 0.06 m between the two sightings */
        assert_int_equal(lslam3_counters(f)->numeric_faults, 0);
        free(f);
    }
}

/* FastSLAM 2.0's pose Gaussian between scans is checked after a scan like the dense filter: a
 * rounding-negative variance (the fuzzer's -1.4e-45, test/fuzz/regressions/ingest3) set to 0
 * and counted, a non-finite entry faulting the particle */
static void fastslam2_pose_gaussian_is_checked(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    ring_params(&prm, LSLAM_FILTER_FASTSLAM2);
    prm.n_particles = 3;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 5), LSLAM_OK);
    const float u[6] = {0.5f, 0.0f, 0.0f, 0, 0, 0};
    assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
    assert_int_equal(lslam3_control(f, 100000, u), LSLAM_OK);
    const lslam3_counters_t *c = lslam3_counters(f);
    lslam3_particle_t *p0 = &f->particle[0];
    const size_t q = 4u * 6u + 4u; /* the rotation deviation's y variance (the full 6 x 6) */
    assert_true(p0->P[q] > 0.0f);
    p0->P[q] = -1.4e-45f;
    assert_int_equal(lslam3_observe(f, 100000, NULL, 0, NULL), LSLAM_OK); /* a scan of nothing: the pose stays a Gaussian */
    assert_true(p0->P[q] == 0.0f);
    assert_int_equal(c->psd_repairs, 1);
    assert_int_equal(c->numeric_faults, 0);
    f->particle[1].P[5u * 6u + 5u] = NAN; /* the check reads the variances, O(n) */
    assert_int_equal(lslam3_observe(f, 200000, NULL, 0, NULL), LSLAM_OK);
    assert_int_equal(c->numeric_faults, 1);
    free(f);
}

/* FastSLAM 1.0 draws the translation from the same N(dt Rm v, Q) L-SLAM keeps in its filter: the
 * particles' positions spread as n dt^2 sigma_v^2 per body axis, the mean follows the velocity,
 * and no position covariance is kept (the pose is sampled) */
static void fastslam_draws_the_translation(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.kind = LSLAM_FILTER_FASTSLAM1;
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.n_particles = 100;
    prm.sigma_w_rps[0] = prm.sigma_w_rps[1] = prm.sigma_w_rps[2] = 0.0f;
    prm.sigma_v_mps[0] = 0.1f;
    prm.sigma_v_mps[1] = 0.2f;
    prm.sigma_v_mps[2] = 0.3f;
    const float u[6] = {0.5f, 0, 0, 0, 0, 0};
    const int steps = 50;
    const float dt = 0.1f;
    double var[3] = {0, 0, 0}, mean[3] = {0, 0, 0};
    for (uint64_t seed = 1; seed <= 4; seed++) {
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, seed), LSLAM_OK);
        for (int k = 0; k <= steps; k++) assert_int_equal(lslam3_control(f, (int64_t)k * 100000, u), LSLAM_OK);
        for (uint16_t i = 0; i < prm.n_particles; i++) {
            float p[3], P[6];
            assert_int_equal(lslam3_particle_pose(f, i, p, P, NULL), LSLAM_OK);
            for (int c = 0; c < 6; c++) assert_true(P[c] == 0.0f);
            const double want[3] = {k_p0[0] + steps * dt * 0.5, k_p0[1], k_p0[2]};
            for (int c = 0; c < 3; c++) {
                const double e = p[c] - want[c];
                var[c] += e * e / (4.0 * prm.n_particles);
                mean[c] += e / (4.0 * prm.n_particles);
            }
        }
    }
    for (int c = 0; c < 3; c++) {
        const double want = steps * (double)dt * dt * prm.sigma_v_mps[c] * prm.sigma_v_mps[c];
        print_message("  axis %d: position variance %.3e (expected %.3e), mean offset %.2e\n", c, var[c], want, mean[c]);
        assert_true(fabs(var[c] / want - 1.0) < 0.15);
        assert_true(fabs(mean[c]) < 3.0 * sqrt(want / 400.0));
    }
    free(f);
}

/* FastSLAM 1.0's landmark EKFs with a known pose (no noise at all: every particle on the dead
 * reckoning) and point observations (linear): each landmark's mean and covariance are the
 * information-weighted combination of its sightings p_k + R_k z_k with covariances
 * R_k Q_k R_k^T, in closed form, and the log weight the sum of the innovations' densities */
static void fastslam_landmarks_are_the_linear_posterior(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.kind = LSLAM_FILTER_FASTSLAM1;
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.n_particles = 1;
    prm.known_association = 1;
    for (int c = 0; c < 3; c++) prm.sigma_v_mps[c] = prm.sigma_w_rps[c] = 0.0f;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 1), LSLAM_OK);
    const float lm[2][3] = {{4.0f, 3.0f, 3.5f}, {3.0f, 0.5f, 2.0f}};
    float p[3], R[9];
    const float u[6] = {0.3f, 0.05f, 0.0f, 0.1f, -0.05f, 0.2f};
    double info[2][3][3] = {{{0}}}, ivec[2][3] = {{0}};
    for (int k = 0; k < 30; k++) {
        const int64_t t = (int64_t)k * 100000;
        assert_int_equal(lslam3_control(f, t, u), LSLAM_OK);
        assert_int_equal(lslam3_particle_pose(f, 0, p, NULL, R), LSLAM_OK); /* the pose: noise-free, known */
        lslam3_point_t pts[2];
        for (int j = 0; j < 2; j++) {
            const float dw[3] = {lm[j][0] - p[0], lm[j][1] - p[1], lm[j][2] - p[2]};
            for (int i = 0; i < 3; i++) pts[j].z[i] = R[i] * dw[0] + R[3 + i] * dw[1] + R[6 + i] * dw[2] +
                                                     0.05f * sinf((float)(7 * k + 3 * i + j));
            const float Q[6] = {0.01f + 0.002f * (float)j, 0.001f, -0.002f, 0.02f, 0.003f, 0.015f};
            memcpy(pts[j].Q, Q, sizeof(Q));
            pts[j].id = (uint32_t)j;
            /* the sighting in the world: w = p + R z, covariance R Q R^T; its information */
            double Rw[3][3], Qb[3][3] = {{Q[0], Q[1], Q[2]}, {Q[1], Q[3], Q[4]}, {Q[2], Q[4], Q[5]}}, W[3][3], w[3];
            for (int a = 0; a < 3; a++) {
                w[a] = p[a];
                for (int b = 0; b < 3; b++) w[a] += (double)R[3 * a + b] * pts[j].z[b];
            }
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++) {
                    Rw[a][b] = 0;
                    for (int c = 0; c < 3; c++)
                        for (int d = 0; d < 3; d++) Rw[a][b] += (double)R[3 * a + c] * Qb[c][d] * R[3 * b + d];
                }
            inv3(Rw, W);
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++) {
                    info[j][a][b] += W[a][b];
                    ivec[j][a] += W[a][b] * w[b];
                }
        }
        assert_int_equal(lslam3_observe_points(f, t, pts, 2, NULL), LSLAM_OK);
    }
    for (int j = 0; j < 2; j++) {
        /* closed form: P = (sum W)^-1, m = P sum W w */
        double (*I)[3] = info[j], C[3][3];
        inv3(I, C);
        float m[3], P[6];
        uint32_t id;
        assert_int_equal(lslam3_landmark_get(f, 0, (uint16_t)j, m, P, &id), LSLAM_OK);
        assert_int_equal(id, (uint32_t)j);
        const float Pw[6] = {(float)C[0][0], (float)C[0][1], (float)C[0][2], (float)C[1][1], (float)C[1][2], (float)C[2][2]};
        for (int a = 0; a < 3; a++) {
            double mm = 0;
            for (int b = 0; b < 3; b++) mm += C[a][b] * ivec[j][b];
            assert_true(fabs(m[a] - mm) < 2e-4);
        }
        for (int q = 0; q < 6; q++) assert_true(fabsf(P[q] - Pw[q]) < 1e-3f * (fabsf(Pw[q]) + 1e-3f));
    }
    assert_int_equal(lslam3_counters(f)->updates, 58);
    free(f);
}

/* FastSLAM 2.0's proposal is the pose's Kalman posterior given the scan, and the pose is drawn
 * from it: a landmark mapped from the start, then a drive with velocity noise only (rotation
 * known) and one sighting of it (a body point: linear) - every particle has the same predicted
 * Gaussian, so the drawn positions must have the posterior's mean and covariance, computed here
 * in closed form: Sigma' = (Sigma^-1 + R W R^T)^-1 with W = (R^T P_l R + Q)^-1 */
static void fastslam2_draws_from_the_posterior(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.kind = LSLAM_FILTER_FASTSLAM2;
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.n_particles = 100;
    prm.known_association = 1;
    prm.resample_ess_frac = 0.0f; /* keep every draw */
    for (int c = 0; c < 3; c++) prm.sigma_w_rps[c] = 0.0f;
    prm.sigma_v_mps[0] = 0.15f;
    prm.sigma_v_mps[1] = 0.1f;
    prm.sigma_v_mps[2] = 0.05f;
    const float u[6] = {0.5f, 0, 0, 0, 0, 0};
    const float Q[6] = {0.02f, 0.002f, 0.0f, 0.03f, -0.001f, 0.025f};
    const float lm[3] = {4.0f, 3.0f, 3.5f};
    double sum[3] = {0}, sum2[3][3] = {{0}};
    double mu[3] = {0}, Sp[3][3] = {{0}};
    const int runs = 20;
    for (int seed = 1; seed <= runs; seed++) {
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, (uint64_t)seed), LSLAM_OK);
        assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
        lslam3_point_t pt;
        for (int i = 0; i < 3; i++) pt.z[i] = lm[i] - k_p0[i]; /* R = I */
        memcpy(pt.Q, Q, sizeof(Q));
        pt.id = 1;
        assert_int_equal(lslam3_observe_points(f, 0, &pt, 1, NULL), LSLAM_OK);
        /* 20 steps of 0.1 s at 0.5 m/s along x, then the sighting from the true position */
        assert_int_equal(lslam3_control(f, 2000000, u), LSLAM_OK);
        float pm[3], Pp[6];
        assert_int_equal(lslam3_particle_pose(f, 0, pm, Pp, NULL), LSLAM_OK);
        const double truth[3] = {k_p0[0] + 1.0 + 0.1, k_p0[1] - 0.05, k_p0[2] + 0.02};
        for (int i = 0; i < 3; i++) pt.z[i] = (float)(lm[i] - truth[i]);
        /* the closed form (double): prior N(pm, Sg), z = theta - p with theta ~ N(lm, Q) (the
         * landmark as mapped from the known start: P_l = Q), noise Q: z - (lm - p) ~ N(0, Sg + 2Q) */
        double Sg[3][3] = {{Pp[0], Pp[1], Pp[2]}, {Pp[1], Pp[3], Pp[4]}, {Pp[2], Pp[4], Pp[5]}};
        double T[3][3], Ti[3][3];
        const double Qd[3][3] = {{Q[0], Q[1], Q[2]}, {Q[1], Q[3], Q[4]}, {Q[2], Q[4], Q[5]}};
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) T[a][b] = Sg[a][b] + 2.0 * Qd[a][b];
        inv3(T, Ti);
        /* p | z: mean pm + Sg (-1)... with h(p) = lm - p: K = -Sg T^-1, mean = pm - K... */
        double y[3];
        for (int a = 0; a < 3; a++) y[a] = pt.z[a] - (lm[a] - pm[a]);
        for (int a = 0; a < 3; a++) {
            double d = 0;
            for (int b = 0; b < 3; b++)
                for (int c = 0; c < 3; c++) d += Sg[a][b] * Ti[b][c] * y[c];
            mu[a] = pm[a] - d;
            for (int b = 0; b < 3; b++) {
                double v = Sg[a][b];
                for (int c = 0; c < 3; c++)
                    for (int e = 0; e < 3; e++) v -= Sg[a][c] * Ti[c][e] * Sg[e][b];
                Sp[a][b] = v;
            }
        }
        assert_int_equal(lslam3_observe_points(f, 2000000, &pt, 1, NULL), LSLAM_OK);
        for (uint16_t i = 0; i < prm.n_particles; i++) {
            float p[3], P[6];
            assert_int_equal(lslam3_particle_pose(f, i, p, P, NULL), LSLAM_OK);
            assert_true(P[0] == 0.0f && P[3] == 0.0f && P[5] == 0.0f); /* drawn: no Gaussian left */
            for (int a = 0; a < 3; a++) {
                sum[a] += p[a] - mu[a];
                for (int b = 0; b < 3; b++) sum2[a][b] += (p[a] - mu[a]) * (p[b] - mu[b]);
            }
        }
    }
    const double N = (double)runs * prm.n_particles;
    for (int a = 0; a < 3; a++) {
        const double m = sum[a] / N;
        print_message("  axis %d: drawn mean - posterior %.2e (sd %.2e), variance %.3e (posterior %.3e)\n", a, m,
                      sqrt(Sp[a][a]), sum2[a][a] / N, Sp[a][a]);
    }
    for (int a = 0; a < 3; a++) {
        assert_true(fabs(sum[a] / N) < 4.0 * sqrt(Sp[a][a] / N));
        assert_true(fabs(sum2[a][a] / N / Sp[a][a] - 1.0) < 0.1);
    }
    assert_true(fabs(sum2[0][1] / N - Sp[0][1]) < 0.2 * sqrt(Sp[0][0] * Sp[1][1]));
    free(f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(fastslam2_pose_gaussian_is_checked),
        cmocka_unit_test(fastslam2_weighs_each_match_once),
        cmocka_unit_test(an_aided_rotation_clears_the_pose_gaussians_rotation),
        cmocka_unit_test(fastslam_azimuth_innovation_is_wrapped),
        cmocka_unit_test(fastslam_draws_the_translation),
        cmocka_unit_test(fastslam_landmarks_are_the_linear_posterior),
        cmocka_unit_test(fastslam2_draws_from_the_posterior),
    };
    return cmocka_run_group_tests_name("fastslam3", tests, NULL, NULL);
}
