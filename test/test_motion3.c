/* The 6-DoF motion's pose Gaussian between scans (src/motion3.c) against a double-precision
 * reference, control by control: the covariance over (p, the rotation deviation d, R_true =
 * R exp([d]x)) that FastSLAM 2.0 carries (its 6 x 6) and that L-SLAM's rotation proposal carries
 * (P_pp, Cov(p, d), Seta), each step started from the filter's own state, against
 *   S' = F S F^T + G N G^T,  N = diag(sv^2, sw^2),
 * with F and G the Jacobians - by central differences, not by the filter's closed forms - of the
 * motion itself over the interval (the rigid body; the measured body velocity v and rates w held):
 *   R_true' = R exp([d]x) exp([w dt]x) exp([e dt]x),
 *   p'      = p + dt R exp([d]x) exp([w dt / 2]x) exp([e dt / 2]x) (v + n),
 *   d'      = log(R'^T R_true'),  R' = R exp([w dt]x)
 * (the rate noise e a draw per interval that turns the rotation and, through the midpoint
 * rotation, the translation - docs/algorithm.md 10a); the means (p', R') too. A random initial
 * covariance with an asymmetric position-rotation block, a 3-D velocity, noise on every velocity
 * and rate, intervals of 50-200 ms. */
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
#include "lslam/filter3.h"

static uint64_t g_rng = 0x853c49e6748fea9bull;

typedef struct {
    double R[9];
    double v[3], w[3], dt;
} step_t;

/* the motion from (p = 0 + dp, d) with noise (n, e): out = (p', d') */
static void motion(const step_t *s, const double x[6], const double nz[6], double out[6])
{
    double Rt[9], Rh[9], Rf[9], Rp[9], tmp[9];
    d3_turn(s->R, &x[3], Rt); /* R exp([d]x) */
    const double wh[3] = {0.5 * s->dt * s->w[0], 0.5 * s->dt * s->w[1], 0.5 * s->dt * s->w[2]};
    const double eh[3] = {0.5 * s->dt * nz[3], 0.5 * s->dt * nz[4], 0.5 * s->dt * nz[5]};
    d3_turn(Rt, wh, tmp);
    d3_turn(tmp, eh, Rh); /* the midpoint rotation */
    const double vn[3] = {s->v[0] + nz[0], s->v[1] + nz[1], s->v[2] + nz[2]};
    for (int c = 0; c < 3; c++) out[c] = x[c] + s->dt * (Rh[3 * c] * vn[0] + Rh[3 * c + 1] * vn[1] + Rh[3 * c + 2] * vn[2]);
    const double wf[3] = {s->dt * s->w[0], s->dt * s->w[1], s->dt * s->w[2]};
    const double ef[3] = {s->dt * nz[3], s->dt * nz[4], s->dt * nz[5]};
    d3_turn(Rt, wf, tmp);
    d3_turn(tmp, ef, Rf); /* the true rotation at the end */
    d3_turn(s->R, wf, Rp); /* the mean's */
    double D[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) D[3 * i + j] = Rp[i] * Rf[j] + Rp[3 + i] * Rf[3 + j] + Rp[6 + i] * Rf[6 + j];
    d3_log(D, &out[3]);
}

/* F = d out / d x, G = d out / d noise at 0 (central differences) */
static void jacobians(const step_t *s, double F[36], double G[36])
{
    const double h = 1e-6;
    for (int j = 0; j < 12; j++) {
        double xp[6] = {0}, xm[6] = {0}, np[6] = {0}, nm[6] = {0}, op[6], om[6];
        if (j < 6) {
            xp[j] = h;
            xm[j] = -h;
        } else {
            np[j - 6] = h;
            nm[j - 6] = -h;
        }
        motion(s, xp, np, op);
        motion(s, xm, nm, om);
        for (int i = 0; i < 6; i++) (j < 6 ? F : G)[6 * i + (j % 6)] = (op[i] - om[i]) / (2 * h);
    }
}

/* the filter's pose Gaussian (6 x 6 over p, d) and mean */
static void read_gaussian(const lslam3_filter_t *f, double S[36], double p[3], double R[9])
{
    const lslam3_particle_t *pt = &f->particle[0];
    for (int i = 0; i < 9; i++) R[i] = (double)pt->R[i];
    for (int c = 0; c < 3; c++) p[c] = (double)pt->x[c];
    if (f->prm.kind == LSLAM_FILTER_FASTSLAM2) {
        for (int i = 0; i < 36; i++) S[i] = (double)pt->P[i];
        return;
    }
    for (int c = 0; c < 3; c++) {
        for (int d = 0; d < 3; d++) {
            const int a = c < d ? c : d, b = c < d ? d : c;
            S[6 * c + d] = (double)pt->P[packed_index(LSLAM3_DENSE_DIM, (size_t)c, (size_t)d)];
            S[6 * c + 3 + d] = S[6 * (3 + d) + c] = (double)pt->Cpe[3 * c + d];
            S[6 * (3 + c) + 3 + d] = (double)pt->Seta[a == 0 ? b : a + b + 1];
        }
    }
}

static void write_gaussian(lslam3_filter_t *f, const double S[36])
{
    lslam3_particle_t *pt = &f->particle[0];
    if (f->prm.kind == LSLAM_FILTER_FASTSLAM2) {
        for (int i = 0; i < 36; i++) pt->P[i] = (float)S[i];
        return;
    }
    for (int c = 0; c < 3; c++) {
        for (int d = 0; d < 3; d++) {
            const int a = c < d ? c : d, b = c < d ? d : c;
            if (c <= d) {
                pt->P[packed_index(LSLAM3_DENSE_DIM, (size_t)c, (size_t)d)] = (float)S[6 * c + d];
                pt->Seta[a == 0 ? b : a + b + 1] = (float)S[6 * (3 + c) + 3 + d];
            }
            pt->Cpe[3 * c + d] = (float)S[6 * c + 3 + d];
        }
    }
}

static void pose_gaussian_is_the_motions_linearisation(void **state)
{
    (void)state;
    const lslam_filter_kind_t kinds[2] = {LSLAM_FILTER_FASTSLAM2, LSLAM_FILTER_LSLAM};
    for (int kind = 0; kind < 2; kind++) {
        for (int drive = 0; drive < 4; drive++) {
            lslam3_filter_t *f = calloc(1, sizeof(lslam3_filter_t));
            assert_non_null(f);
            lslam3_params_t prm;
            lslam3_params_default(&prm);
            prm.kind = kinds[kind];
            prm.motion = LSLAM3_MOTION_RIGID;
            prm.n_particles = 1;
            prm.rotation_proposal = 1;
            for (int c = 0; c < 3; c++) {
                prm.sigma_v_mps[c] = (float)(0.05 + 0.1 * d_unif(&g_rng));
                prm.sigma_w_rps[c] = (float)(0.02 + 0.08 * d_unif(&g_rng));
            }
            double R0[9];
            const double a0[3] = {d_gauss(&g_rng), d_gauss(&g_rng), d_gauss(&g_rng)}, I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
            d3_turn(I, a0, R0);
            float R0f[9];
            for (int i = 0; i < 9; i++) R0f[i] = (float)R0[i];
            const float p0[3] = {1.0f, -2.0f, 0.5f};
            assert_int_equal(lslam3_init(f, &prm, p0, R0f, (uint32_t)(7 + drive)), LSLAM_OK);
            /* a random start: every correlation of (p, d) large, the cross block asymmetric */
            double A[36], S0[36];
            for (int i = 0; i < 36; i++) A[i] = d_gauss(&g_rng) * ((i / 6) < 3 ? 0.1 : 0.02);
            for (int i = 0; i < 6; i++)
                for (int j = 0; j < 6; j++) {
                    double v = 0;
                    for (int k = 0; k < 6; k++) v += A[6 * i + k] * A[6 * j + k];
                    S0[6 * i + j] = v;
                }
            write_gaussian(f, S0);
            int64_t t = 0;
            float u[6];
            for (int c = 0; c < 6; c++) u[c] = (float)(c < 3 ? d_gauss(&g_rng) : 0.4 * d_gauss(&g_rng));
            assert_int_equal(lslam3_control(f, t, u), LSLAM_OK);
            double worst = 0, worst_mean = 0, cross = 0;
            for (int k = 0; k < 10; k++) {
                double S[36], p[3];
                step_t s;
                read_gaussian(f, S, p, s.R);
                for (int c = 0; c < 3; c++) {
                    s.v[c] = (double)u[c];
                    s.w[c] = (double)u[3 + c];
                }
                const int64_t dt_us = 50000 + (int64_t)(150000 * d_unif(&g_rng));
                s.dt = (double)dt_us * 1e-6;
                t += dt_us;
                for (int c = 0; c < 6; c++) u[c] = (float)(c < 3 ? d_gauss(&g_rng) : 0.4 * d_gauss(&g_rng)); /* held from t on */
                assert_int_equal(lslam3_control(f, t, u), LSLAM_OK);
                /* the reference over the interval with the control held before t */
                double F[36], G[36], Sr[36], N[6];
                jacobians(&s, F, G);
                for (int c = 0; c < 3; c++) {
                    N[c] = (double)prm.sigma_v_mps[c] * (double)prm.sigma_v_mps[c];
                    N[3 + c] = (double)prm.sigma_w_rps[c] * (double)prm.sigma_w_rps[c];
                }
                for (int i = 0; i < 6; i++) {
                    for (int j = 0; j < 6; j++) {
                        double v = 0;
                        for (int a = 0; a < 6; a++) {
                            v += G[6 * i + a] * N[a] * G[6 * j + a];
                            for (int b = 0; b < 6; b++) v += F[6 * i + a] * S[6 * a + b] * F[6 * j + b];
                        }
                        Sr[6 * i + j] = v;
                    }
                }
                double Sf[36], pf[3], Rf[9], Rr[9];
                read_gaussian(f, Sf, pf, Rf);
                const double wf[3] = {s.dt * s.w[0], s.dt * s.w[1], s.dt * s.w[2]};
                d3_turn(s.R, wf, Rr);
                const double zero[6] = {0};
                double mean[6];
                motion(&s, zero, zero, mean);
                for (int c = 0; c < 3; c++) worst_mean = fmax(worst_mean, fabs(pf[c] - (p[c] + mean[c])));
                for (int i = 0; i < 9; i++) worst_mean = fmax(worst_mean, fabs(Rf[i] - Rr[i]));
                for (int i = 0; i < 6; i++) {
                    for (int j = 0; j < 6; j++) {
                        const double e = fabs(Sf[6 * i + j] - Sr[6 * i + j]) / sqrt(Sr[7 * i] * Sr[7 * j]);
                        worst = fmax(worst, e);
                        if (i < 3 && j >= 3) cross = fmax(cross, fabs(Sr[6 * i + j]) / sqrt(Sr[7 * i] * Sr[7 * j]));
                    }
                }
            }
            print_message("  %s, drive %d: 10 controls, worst entry error %.2e (as a correlation; the position-"
                          "rotation correlations up to %.2f), mean %.2e\n",
                          lslam_filter_name(kinds[kind]), drive, worst, cross, worst_mean);
            assert_true(worst < 2e-5);
            assert_true(worst_mean < 1e-5);
            assert_true(cross > 0.2);
            free(f);
        }
    }
}

/* ---- moved from test_filter3 ---------------------------------------------------------------- */

/* rigid body at rest with rate noise: each particle's rotation deviation is a sum of n
 * independent body rotations dt sigma_w N(0, I), to first order N(0, n dt^2 sigma_w^2 I) per axis;
 * 100 particles x 3 seeds, the sample variances within 15 % (sampling error 8 %) */
static void rotations_spread_as_the_rate_noise(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.rotation_proposal = 0; /* the rates drawn from the motion model at every control */
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.n_particles = 100;
    prm.sigma_w_rps[0] = 0.02f;
    prm.sigma_w_rps[1] = 0.04f;
    prm.sigma_w_rps[2] = 0.03f;
    const float u[6] = {0};
    const int steps = 50;
    const float dt = 0.1f;
    double var[3] = {0, 0, 0};
    for (uint64_t seed = 1; seed <= 3; seed++) {
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, seed), LSLAM_OK);
        for (int k = 0; k <= steps; k++) {
            assert_int_equal(lslam3_control(f, (int64_t)((double)k * dt * 1e6 + 0.5), u), LSLAM_OK);
        }
        for (uint16_t i = 0; i < prm.n_particles; i++) {
            float R[9], w[3];
            assert_int_equal(lslam3_particle_pose(f, i, NULL, NULL, R), LSLAM_OK);
            rot_dev(R, w);
            for (int c = 0; c < 3; c++) var[c] += (double)w[c] * w[c] / (3.0 * prm.n_particles);
        }
    }
    for (int c = 0; c < 3; c++) {
        const double want = steps * (double)dt * dt * prm.sigma_w_rps[c] * prm.sigma_w_rps[c];
        print_message("  axis %d: rotation variance %.3e, expected %.3e\n", c, var[c], want);
        assert_true(fabs(var[c] / want - 1.0) < 0.15);
    }
    /* and the position did not move (at rest, no velocity noise in the mean) */
    float p[3];
    assert_int_equal(lslam3_particle_pose(f, 7, p, NULL, NULL), LSLAM_OK);
    assert_true(p[0] == k_p0[0] && p[1] == k_p0[1] && p[2] == k_p0[2]);
    free(f);
}

static uint64_t g_mc = 88172645463325252ull;
#define mc_normal() d_gauss(&g_mc)

/* The 6-DoF pose Gaussian between scans - FastSLAM 2.0's pose and L-SLAM's position with its
 * rotation proposal's deviation - after the controls of a rigid body translating in 3-D (a
 * lateral and a vertical velocity, turning about every axis, noise on the velocity and every
 * rate), against the sample covariance of 20 000 draws of the motion itself (each interval's
 * rates and velocity drawn, the rotation turned exactly in double, the translation at the
 * interval's midpoint rotation). Four drives: ten controls 0.1 s apart (the cross terms the
 * Jacobians carry over many intervals), three 0.2 s apart (those one interval's rate noise
 * makes: it turns the rotation and, through the midpoint, the translation), and one and two
 * controls with the rates' noise alone (the translation's covariance then all the midpoint
 * rotation's error turning the velocity, and the Jacobian's half turn carrying it on). Every entry of the
 * 6 x 6 [dp, dtheta] (R_true = R exp([dtheta]x)) within 0.04 of the draws' as a correlation (the
 * sampling error is about 0.01; without the in-interval cross term the three-control drive is off
 * by 0.09), the position-rotation correlations above 0.25 (so a cross term left out, transposed
 * or of the wrong sign cannot hide under the tolerance), the mean within 3 mm / 1 mrad. */
static void pose_gaussian_drive(int steps, double dt, const float u[6], const float sv[3], const float sw[3], double tol)
{
    /* the draws */
    enum { N = 20000 };
    double (*dev)[6] = malloc(sizeof(double[6]) * N);
    assert_non_null(dev);
    for (int s = 0; s < N; s++) {
        double R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        double p[3] = {k_p0[0], k_p0[1], k_p0[2]};
        for (int k = 0; k < steps; k++) {
            double v[3], w[3];
            for (int c = 0; c < 3; c++) {
                v[c] = u[c] + sv[c] * mc_normal();
                w[c] = u[3 + c] + sw[c] * mc_normal();
            }
            double Rm[9];
            memcpy(Rm, R, sizeof(Rm));
            const double half[3] = {0.5 * dt * w[0], 0.5 * dt * w[1], 0.5 * dt * w[2]};
            d3_turn(Rm, half, Rm);
            for (int c = 0; c < 3; c++) {
                p[c] += dt * (Rm[3 * c] * v[0] + Rm[3 * c + 1] * v[1] + Rm[3 * c + 2] * v[2]);
            }
            const double whole[3] = {dt * w[0], dt * w[1], dt * w[2]};
            d3_turn(R, whole, R);
        }
        for (int c = 0; c < 3; c++) {
            dev[s][c] = p[c];
        }
        /* the rotation kept as its rotation vector (against I; rebuilt against the filter's mean) */
        double a[3];
        d3_log(R, a);
        dev[s][3] = a[0];
        dev[s][4] = a[1];
        dev[s][5] = a[2];
    }
    const lslam_filter_kind_t kinds[2] = {LSLAM_FILTER_FASTSLAM2, LSLAM_FILTER_LSLAM_EXACT};
    for (int v = 0; v < 2; v++) {
        lslam3_filter_t *f = new_filter3();
        lslam3_params_t prm;
        lslam3_params_default(&prm);
        prm.kind = kinds[v];
        prm.motion = LSLAM3_MOTION_RIGID;
        prm.rotation_proposal = 1;
        prm.n_particles = 1;
        for (int c = 0; c < 3; c++) {
            prm.sigma_v_mps[c] = sv[c];
            prm.sigma_w_rps[c] = sw[c];
        }
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
        for (int k = 0; k <= steps; k++) {
            assert_int_equal(lslam3_control(f, (int64_t)((double)k * dt * 1e6 + 0.5), u), LSLAM_OK);
        }
        const lslam3_particle_t *pt = &f->particle[0];
        double S[6][6];
        for (int i = 0; i < 6; i++) {
            for (int j = 0; j < 6; j++) {
                if (v == 0) {
                    S[i][j] = pt->P[6 * i + j];
                } else if (i < 3 && j < 3) { /* the dense filter's position block (packed rows) */
                    const int a = i < j ? i : j, b = i < j ? j : i;
                    S[i][j] = pt->P[a * LSLAM3_DENSE_DIM - a * (a - 1) / 2 + (b - a)];
                } else if (i < 3) {
                    S[i][j] = pt->Cpe[3 * i + (j - 3)];
                } else if (j < 3) {
                    S[i][j] = pt->Cpe[3 * j + (i - 3)];
                } else {
                    const int a = (i < j ? i : j) - 3, b = (i < j ? j : i) - 3;
                    S[i][j] = pt->Seta[a == 0 ? b : a + b + 1];
                }
            }
        }
        /* the draws' deviations from the filter's mean: dp, and log(Rf^T R_draw) - the draws kept
         * their rotation as log(R) against I, so R_draw = exp(a) is rebuilt */
        double Rf[9];
        for (int i = 0; i < 9; i++) Rf[i] = pt->R[i];
        double C[6][6] = {{0}};
        double mean_dp[3] = {0, 0, 0}, mean_dth[3] = {0, 0, 0};
        for (int s = 0; s < N; s++) {
            double Rd[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
            d3_turn(Rd, &dev[s][3], Rd);
            double M[9];
            for (int i = 0; i < 3; i++) {
                for (int j = 0; j < 3; j++) {
                    M[3 * i + j] = Rf[i] * Rd[j] + Rf[3 + i] * Rd[3 + j] + Rf[6 + i] * Rd[6 + j];
                }
            }
            double e[6];
            for (int c = 0; c < 3; c++) e[c] = dev[s][c] - pt->x[c];
            d3_log(M, &e[3]);
            for (int c = 0; c < 3; c++) {
                mean_dp[c] += e[c] / N;
                mean_dth[c] += e[3 + c] / N;
            }
            for (int i = 0; i < 6; i++) {
                for (int j = 0; j < 6; j++) C[i][j] += e[i] * e[j] / N;
            }
        }
        double worst = 0.0, cross = 0.0;
        for (int i = 0; i < 6; i++) {
            for (int j = 0; j < 6; j++) {
                const double sc = sqrt(C[i][i] * C[j][j]);
                worst = fmax(worst, fabs(C[i][j] - S[i][j]) / sc);
                if (i < 3 && j >= 3) cross = fmax(cross, fabs(C[i][j]) / sc);
            }
        }
        print_message("  %d controls %.1f s apart, %s: largest difference as a correlation %.4f (tolerance %.2f), "
                      "largest position-rotation correlation %.2f; mean offset %.4f m, %.5f rad\n", steps, dt,
                      lslam_filter_name(kinds[v]), worst, tol, cross,
                      sqrt(mean_dp[0] * mean_dp[0] + mean_dp[1] * mean_dp[1] + mean_dp[2] * mean_dp[2]),
                      sqrt(mean_dth[0] * mean_dth[0] + mean_dth[1] * mean_dth[1] + mean_dth[2] * mean_dth[2]));
        assert_true(cross > 0.25);
        assert_true(worst < tol);
        for (int c = 0; c < 3; c++) {
            assert_true(fabs(mean_dp[c]) < 0.003 && fabs(mean_dth[c]) < 0.001);
        }
        free(f);
    }
    free(dev);
}

static void pose_gaussian_matches_the_motion(void **state)
{
    (void)state;
    const float u[6] = {2.0f, 0.6f, -0.4f, 0.15f, -0.25f, 0.35f};
    const float sv[3] = {0.2f, 0.15f, 0.1f};
    const float sw[3] = {0.06f, 0.05f, 0.08f};
    pose_gaussian_drive(10, 0.1, u, sv, sw, 0.04);
    pose_gaussian_drive(3, 0.2, u, sv, sw, 0.04);
    /* the rates' noise alone (no velocity noise): the translation's covariance is all the
     * midpoint rotation's error turning the velocity, dt^2 Rm [v]x A [v]x^T Rm^T */
    const float none[3] = {0.0f, 0.0f, 0.0f};
    const float sw_big[3] = {0.3f, 0.25f, 0.35f};
    pose_gaussian_drive(1, 0.2, u, none, sw_big, 0.04);
    pose_gaussian_drive(2, 0.2, u, none, sw_big, 0.04); /* and the Jacobian's half turn carrying it */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(pose_gaussian_is_the_motions_linearisation),
        cmocka_unit_test(pose_gaussian_matches_the_motion),
        cmocka_unit_test(rotations_spread_as_the_rate_noise),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
