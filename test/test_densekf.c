/* The dense filters' algebra, D = 2 and 3 (src/densekf.h, dkf_eta.h, dkf_draw.h, active.h) against
 * closed forms computed here in double: the packed layout's covariance repair, the bounded
 * variants' covariance intersection (the robot-explained part, the weight, the re-entry's joint
 * covariance bounding every cross-covariance), the proposals' two orders of drawing the deviation
 * against the joint Gaussian posterior, a pass of updates against the updates in turn, the
 * landmark given a drawn robot position (the sampled association) against the conditional
 * Gaussian, the re-entry appended to the active set, the deviation drawn from its conditionals. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <math.h>
#include <string.h>

#include "active.h"
#include "densekf.h"
#include "dkf_draw.h"
#include "dkf_eta.h"
#include "lslam/rng.h"
#include "mat.h"

/* the dense filters' layout (densekf.h): the upper triangle of the full n x n A (row stride sa)
 * packed for a capacity of st states */
static void pack_upper(const float *A, int n, int sa, int st, float *Pk)
{
    for (int i = 0; i < n; i++)
        for (int j = i; j < n; j++) LSLAM_DKF(Pk, (uint16_t)st, i, j) = A[i * sa + j];
}

static void repair_bounds_the_correlation(void **state)
{
    (void)state;
    float edge[3] = {1.0f, -2.0f, 4.0f}; /* |b| = sqrt(a c): a covariance already */
    assert_int_equal(sym2_repair(edge), 0);
    float neg2[3] = {1.0f, -3.0f, 4.0f};
    assert_int_equal(sym2_repair(neg2), 1);
    assert_true(fabsf(neg2[1] + 2.0f) < 1e-6f);
    float pos[3] = {1.0f, 3.0f, 4.0f};
    assert_int_equal(sym2_repair(pos), 1);
    assert_true(fabsf(pos[1] - 2.0f) < 1e-6f);
    float diag[3] = {-1.0f, 0.0f, 0.0f};
    assert_int_equal(sym2_repair(diag), 1);
    assert_true(diag[0] >= 1e-12f && diag[2] >= 1e-12f);
    float good[3] = {1.0f, 0.5f, 1.0f};
    assert_int_equal(sym2_repair(good), 0);
    assert_true(good[0] == 1.0f && good[1] == 0.5f && good[2] == 1.0f);
    float nan3[3] = {NAN, 0.0f, 1.0f};
    assert_int_equal(sym2_repair(nan3), 0); /* left to the caller's fault handling */
    assert_true(sym2_pd(good));
    assert_false(sym2_pd(pos) && pos[1] > 2.0f);
}

/* 1 when the n x n M (double, row-major) is positive semi-definite within tol (Cholesky of
 * M + tol I) */
static int psd(const double *M, int n, double tol)
{
    double L[36] = {0};
    for (int i = 0; i < n; i++) {
        for (int j = 0; j <= i; j++) {
            double v = M[i * n + j] + (i == j ? tol : 0.0);
            for (int k = 0; k < j; k++) v -= L[i * n + k] * L[j * n + k];
            if (i == j) {
                if (!(v > 0.0)) return 0;
                L[i * n + i] = sqrt(v);
            } else {
                L[i * n + j] = v / L[j * n + j];
            }
        }
    }
    return 1;
}

/* a frozen landmark's covariance intersection, D = 2 and 3, on random joint covariances
 * J = [Ppp C^T; C Pll] of the robot and a landmark: dep is C Ppp^-1 C^T; for any weight the
 * re-entry's blockdiag(Ppp / w, Pll + dep w / (1 - w)) bounds J (J's cross-covariance unknown to
 * it), and with less than dep it would not; scale and append build exactly that matrix; the
 * weight goes to its ends where the landmark is much surer or much less sure than the robot */
static void covariance_intersection_bounds_the_joint(void **state)
{
    (void)state;
    lslam_rng_t r;
    lslam_rng_seed(&r, 77);
    int failed_when_short = 0;
    for (int D = 2; D <= 3; D++) {
        const int n = 2 * D, nq = D == 2 ? 3 : 6;
        for (int trial = 0; trial < 200; trial++) {
            double Lf[36] = {0}, J[36];
            for (int i = 0; i < n; i++)
                for (int j = 0; j <= i; j++)
                    Lf[i * n + j] = i == j ? 0.2 + lslam_rng_uniform(&r) : 2.0 * lslam_rng_uniform(&r) - 1.0;
            float P[36];
            for (int i = 0; i < n; i++)
                for (int j = 0; j < n; j++) {
                    double v = 0;
                    for (int k = 0; k < n; k++) v += Lf[i * n + k] * Lf[j * n + k];
                    P[i * n + j] = (float)v;
                }
            for (int i = 0; i < n; i++)
                for (int j = 0; j < n; j++) J[i * n + j] = 0.5 * ((double)P[i * n + j] + (double)P[j * n + i]);
            float Pp[6], Pl[6], dep[6];
            for (int c = 0; c < D; c++)
                for (int d = c; d < D; d++) {
                    Pp[lslam_sym_index(D, c, d)] = P[c * n + d];
                    Pl[lslam_sym_index(D, c, d)] = P[(D + c) * n + D + d];
                }
            float Pk[21];
            pack_upper(P, n, n, n, Pk);
            lslam_dkf_dep(Pk, (uint16_t)n, D, (uint16_t)D, Pl, dep);
            /* the closed form in double */
            double Ppd[9], Ppi[9], Cd[9], depd[9];
            for (int c = 0; c < D; c++)
                for (int d = 0; d < D; d++) {
                    Ppd[c * D + d] = J[c * n + d];
                    Cd[c * D + d] = J[(D + c) * n + d];
                }
            if (D == 2) {
                const double det = Ppd[0] * Ppd[3] - Ppd[1] * Ppd[2];
                Ppi[0] = Ppd[3] / det, Ppi[1] = -Ppd[1] / det, Ppi[2] = -Ppd[2] / det, Ppi[3] = Ppd[0] / det;
            } else {
                const double *a = Ppd;
                const double det = a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6]) +
                                   a[2] * (a[3] * a[7] - a[4] * a[6]);
                Ppi[0] = (a[4] * a[8] - a[5] * a[7]) / det, Ppi[1] = (a[2] * a[7] - a[1] * a[8]) / det;
                Ppi[2] = (a[1] * a[5] - a[2] * a[4]) / det, Ppi[3] = (a[5] * a[6] - a[3] * a[8]) / det;
                Ppi[4] = (a[0] * a[8] - a[2] * a[6]) / det, Ppi[5] = (a[2] * a[3] - a[0] * a[5]) / det;
                Ppi[6] = (a[3] * a[7] - a[4] * a[6]) / det, Ppi[7] = (a[1] * a[6] - a[0] * a[7]) / det;
                Ppi[8] = (a[0] * a[4] - a[1] * a[3]) / det;
            }
            for (int c = 0; c < D; c++)
                for (int d = 0; d < D; d++) {
                    double v = 0;
                    for (int k = 0; k < D; k++)
                        for (int l = 0; l < D; l++) v += Cd[c * D + k] * Ppi[k * D + l] * Cd[d * D + l];
                    depd[c * D + d] = v;
                }
            for (int c = 0; c < D; c++)
                for (int d = c; d < D; d++) {
                    const double e = depd[c * D + d];
                    assert_true(fabs((double)dep[lslam_sym_index(D, c, d)] - e) < 2e-3 * (1.0 + fabs(e)));
                }
            float Q[6] = {0};
            for (int c = 0; c < D; c++) Q[lslam_sym_index(D, c, c)] = 0.01f;
            const float w = lslam_dkf_ci_weight(D, Pp, Pl, dep, Q, 0.05f, 0.95f);
            assert_true(w >= 0.05f && w <= 0.95f);
            for (int shortfall = 0; shortfall <= 1; shortfall++) {
                /* the re-entry as the filters build it: the robot's block scaled, the landmark
                 * appended uncorrelated */
                float Pd[21] = {0}, x[6] = {0};
                for (int c = 0; c < D; c++)
                    for (int d = c; d < D; d++) LSLAM_DKF(Pd, (uint16_t)n, c, d) = P[c * n + d];
                lslam_dkf_scale(Pd, (uint16_t)n, (uint16_t)D, w);
                const float iv = w / (1.0f - w);
                float C[6];
                for (int q = 0; q < nq; q++) C[q] = Pl[q] + (shortfall ? 0.5f : 1.0f) * dep[q] * iv;
                const float m[3] = {1, 2, 3};
                lslam_dkf_append(x, Pd, (uint16_t)n, (uint16_t)D, D, m, C, 0);
                double M[36];
                for (int i = 0; i < n; i++)
                    for (int j = 0; j < n; j++) {
                        const int ri = i < D, rj = j < D;
                        double want = 0.0; /* blockdiag(Pp / w, C) */
                        if (ri && rj) want = (double)P[i * n + j] / (double)w;
                        if (!ri && !rj) {
                            const int c = i - D, d = j - D;
                            want = C[c <= d ? lslam_sym_index(D, c, d) : lslam_sym_index(D, d, c)];
                        }
                        const double got = lslam_dkf_get(Pd, (uint16_t)n, (uint32_t)i, (uint32_t)j);
                        assert_true(fabs(got - want) <= 1e-6 * (1.0 + fabs(want)));
                        M[i * n + j] = got - J[i * n + j];
                    }
                const int bound = psd(M, n, 1e-4);
                if (!shortfall) {
                    assert_true(bound);
                } else {
                    failed_when_short += !bound;
                }
            }
        }
        /* the weight's ends: a landmark much surer than the robot but for a large robot-explained
         * part (which the weight inflates by w / (1 - w)) takes the least (w = min); an
         * uncorrelated, useless one the most (w = max: the robot's side kept nearly as it is) */
        float big[6] = {0}, tiny[6] = {0}, one[6] = {0};
        const float zero[6] = {0};
        for (int c = 0; c < D; c++) {
            big[lslam_sym_index(D, c, c)] = 100.0f;
            tiny[lslam_sym_index(D, c, c)] = 1e-4f;
            one[lslam_sym_index(D, c, c)] = 1.0f;
        }
        assert_true(fabsf(lslam_dkf_ci_weight(D, one, tiny, one, tiny, 0.05f, 0.95f) - 0.05f) < 1e-6f);
        assert_true(fabsf(lslam_dkf_ci_weight(D, one, big, zero, tiny, 0.05f, 0.95f) - 0.95f) < 1e-6f);
    }
    print_message("  with half the robot-explained part: no bound in %d of 400 cases\n", failed_when_short);
    assert_true(failed_when_short > 100);
}

/* Cholesky solve in double of the SPD n x n A (row-major) for the k right-hand columns of B
 * (row-major n x k), in place; returns log det A */
static double chol_solve(double *A, int n, double *B, int k)
{
    double logdet = 0;
    for (int j = 0; j < n; j++) {
        for (int t = 0; t < j; t++) A[j * n + j] -= A[j * n + t] * A[j * n + t];
        assert_true(A[j * n + j] > 0);
        A[j * n + j] = sqrt(A[j * n + j]);
        logdet += 2 * log(A[j * n + j]);
        for (int i = j + 1; i < n; i++) {
            for (int t = 0; t < j; t++) A[i * n + j] -= A[i * n + t] * A[j * n + t];
            A[i * n + j] /= A[j * n + j];
        }
    }
    for (int c = 0; c < k; c++) {
        for (int i = 0; i < n; i++) {
            for (int t = 0; t < i; t++) B[i * k + c] -= A[i * n + t] * B[t * k + c];
            B[i * k + c] /= A[i * n + i];
        }
        for (int i = n; i-- > 0;) {
            for (int t = i + 1; t < n; t++) B[i * k + c] -= A[t * n + i] * B[t * k + c];
            B[i * k + c] /= A[i * n + i];
        }
    }
    return logdet;
}

/* The proposal's two exact orders (densekf.h) against the joint Gaussian in double: a random
 * state [p, K landmarks] correlated with the deviation eta through p only, m observations
 * theta - p - J eta (landmarks repeated too). The stacked order (eta's posterior from the stacked
 * innovation, the draw, the prior conditioned on it, the updates without eta) and the augmented
 * one (eta appended, the updates, the state conditioned on the draw) give the same weight, the
 * same eta from the same normals, and the state of the double posterior given z and that eta;
 * the planar case E = 1, the 6-DoF one E = 3 */
static void both_orders_of_the_proposal_are_the_posterior(void **state)
{
    (void)state;
    enum { K = 5, MMAX = 8, NMAX = 3 + 3 * K + 3 };
    lslam_rng_t r;
    lslam_rng_seed(&r, 2026);
    double worst = 0;
    for (int D = 2; D <= 3; D++) {
        const int E = D == 2 ? 1 : 3, nq = D == 2 ? 3 : 6, n = D + D * K, N = n + E;
        for (int trial = 0; trial < 60; trial++) {
            /* [p1 (D), eta (E)] joint, p2 (D) and w (D K) independent: p = p1 + p2, theta = F p2 + w */
            double L[NMAX * NMAX] = {0}, S[NMAX * NMAX] = {0};
            const int a = D + E;
            for (int i = 0; i < a; i++)
                for (int j = 0; j <= i; j++) L[i * a + j] = i == j ? 0.1 + 0.3 * lslam_rng_uniform(&r) : 0.2 * (lslam_rng_uniform(&r) - 0.5);
            /* T: the linear map from the independent standard normals [u1 (D + E), u2 (D), u3 (D K)] */
            const int U = a + D + D * K;
            double Tm[NMAX * 40] = {0};
            for (int c = 0; c < D; c++) {
                for (int k = 0; k < a; k++) Tm[c * U + k] = L[c * a + k];          /* p1 */
                Tm[c * U + a + c] = 0.3 + 0.5 * lslam_rng_uniform(&r);              /* p2 */
            }
            for (int q = 0; q < E; q++)
                for (int k = 0; k < a; k++) Tm[(n + q) * U + k] = L[(D + q) * a + k]; /* eta */
            /* 6-DoF, every fourth trial: the deviation's first component without variance (drawn
             * at its mean, carrying nothing: the later components' rows of the pass move up) */
            if (E == 3 && trial % 4 == 3)
                for (int k = 0; k < U; k++) Tm[n * U + k] = 0.0;
            for (int l = 0; l < K; l++)
                for (int c = 0; c < D; c++) {
                    const int row = D + D * l + c;
                    for (int d = 0; d < D; d++) Tm[row * U + a + d] = Tm[d * U + a + d] * (lslam_rng_uniform(&r) - 0.3);
                    Tm[row * U + a + D + D * l + c] = 0.1 + 0.5 * lslam_rng_uniform(&r);
                }
            for (int i = 0; i < N; i++)
                for (int j = 0; j < N; j++)
                    for (int k = 0; k < U; k++) S[i * N + j] += Tm[i * U + k] * Tm[j * U + k];
            double mu[NMAX] = {0};
            for (int i = 0; i < n; i++) mu[i] = 4.0 * (lslam_rng_uniform(&r) - 0.5);
            /* the float state and the deviation's prior as the filters keep them */
            float x[NMAX], P[LSLAM_DKF_PACKED(NMAX)], Se[9], Cpe[9];
            for (int i = 0; i < n; i++) {
                x[i] = (float)mu[i];
                for (int j = i; j < n; j++) LSLAM_DKF(P, NMAX, i, j) = (float)S[i * N + j];
            }
            for (int q = 0; q < E; q++) {
                for (int t = 0; t < E; t++) Se[E * q + t] = (float)S[(n + q) * N + n + t];
                for (int c = 0; c < D; c++) Cpe[E * c + q] = (float)S[c * N + n + q];
            }
            /* m observations of random landmarks */
            const int m = 1 + (int)(lslam_rng_uniform(&r) * (MMAX - 0.01));
            uint16_t at[MMAX];
            float z[3 * MMAX], Q[6 * MMAX], J[9 * MMAX];
            for (int k = 0; k < m; k++) {
                at[k] = (uint16_t)(D + D * (int)(lslam_rng_uniform(&r) * (K - 0.01)));
                for (int c = 0; c < D; c++) z[D * k + c] = x[at[k] + c] - x[c] + (float)(0.5 * (lslam_rng_uniform(&r) - 0.5));
                for (int q = 0; q < D * E; q++) J[D * E * k + q] = 3.0f * (lslam_rng_uniform(&r) - 0.5f);
                float Qf[6];
                for (int q = 0; q < nq; q++) Qf[q] = 0.0f;
                for (int c = 0; c < D; c++) Qf[lslam_sym_index(D, c, c)] = 0.01f + 0.05f * lslam_rng_uniform(&r);
                Qf[lslam_sym_index(D, 0, 1)] = 0.3f * sqrtf(Qf[0] * Qf[lslam_sym_index(D, 1, 1)]);
                for (int q = 0; q < nq; q++) Q[nq * k + q] = Qf[q];
            }
            /* the double posterior: H w = theta - p - J eta over w = [x, eta] */
            const int Nz = D * m;
            double H[24 * NMAX] = {0}, Sz[24 * 24], B[24 * (NMAX + 1)], y[24];
            for (int k = 0; k < m; k++)
                for (int c = 0; c < D; c++) {
                    const int row = D * k + c;
                    H[row * N + at[k] + c] = 1;
                    H[row * N + c] = -1;
                    for (int q = 0; q < E; q++) H[row * N + n + q] = -J[D * E * k + E * c + q];
                    y[row] = z[row] - (mu[at[k] + c] - mu[c]);
                }
            double HS[24 * NMAX] = {0};
            for (int i = 0; i < Nz; i++)
                for (int j = 0; j < N; j++)
                    for (int k = 0; k < N; k++) HS[i * N + j] += H[i * N + k] * S[k * N + j];
            for (int i = 0; i < Nz; i++)
                for (int j = 0; j < Nz; j++) {
                    double v = 0;
                    for (int k = 0; k < N; k++) v += HS[i * N + k] * H[j * N + k];
                    const int ki = i / D, kj = j / D, c = i % D, d = j % D;
                    if (ki == kj) v += Q[nq * ki + (c <= d ? lslam_sym_index(D, c, d) : lslam_sym_index(D, d, c))];
                    Sz[i * Nz + j] = v;
                }
            /* B = [y, H S] columns: S^-1 y and S^-1 H S */
            const int nb = N + 1;
            for (int i = 0; i < Nz; i++) {
                B[i * nb] = y[i];
                for (int j = 0; j < N; j++) B[i * nb + 1 + j] = HS[i * N + j];
            }
            double Sc[24 * 24];
            memcpy(Sc, Sz, sizeof(Sc));
            const double logdet = chol_solve(Sc, Nz, B, nb);
            double d2 = 0, post[NMAX], Pst[NMAX * NMAX];
            for (int i = 0; i < Nz; i++) d2 += y[i] * B[i * nb];
            const double ll = -0.5 * d2 - 0.5 * logdet - 0.5 * Nz * log(2 * M_PI);
            for (int j = 0; j < N; j++) {
                post[j] = mu[j];
                for (int i = 0; i < Nz; i++) post[j] += HS[i * N + j] * B[i * nb];
                for (int k = 0; k < N; k++) {
                    double v = S[j * N + k];
                    for (int i = 0; i < Nz; i++) v -= HS[i * N + j] * B[i * nb + 1 + k];
                    Pst[j * N + k] = v;
                }
            }
            /* order 1: stacked */
            float x1[NMAX], P1[LSLAM_DKF_PACKED(NMAX)], W[LSLAM_PROPOSAL_STACK * LSLAM_PROPOSAL_STACK];
            float M[(LSLAM_DKF_PASS_ROWS + 3) * NMAX], G[(LSLAM_DKF_PASS_ROWS + 3) * NMAX];
            memcpy(x1, x, sizeof(x));
            memcpy(P1, P, sizeof(P));
            float mu1[3], Sig1[9], eta1[3];
            const float ll1 = lslam_dkf_eta_posterior(x1, P1, NMAX, D, E, Se, Cpe, (uint16_t)m, at, z, Q, J, W, mu1, Sig1);
            for (int q = 0; q < E; q++) {
                assert_true(fabs(mu1[q] - post[n + q]) < 2e-3 * (1 + sqrt(S[(n + q) * N + n + q])));
                for (int t = 0; t < E; t++) assert_true(fabs(Sig1[E * q + t] - Pst[(n + q) * N + n + t]) < 2e-3 * S[(n + q) * N + n + q] + 1e-6);
            }
            lslam_rng_t r1;
            lslam_rng_seed(&r1, (uint64_t)(trial + 1));
            lslam_dkf_eta_draw(E, mu1, Sig1, &r1, eta1);
            lslam_dkf_eta_condition_prior(x1, P1, NMAX, D, E, Se, Cpe, eta1);
            /* the m updates given the draw, in the passes of lslam_dkf_update_all */
            float zk[3 * MMAX];
            for (int k = 0; k < m; k++) {
                for (int c = 0; c < D; c++) {
                    zk[D * k + c] = z[D * k + c];
                    for (int q = 0; q < E; q++) zk[D * k + c] += J[D * E * k + E * c + q] * eta1[q];
                }
            }
            assert_false(isnan(lslam_dkf_update_all(x1, P1, NMAX, (uint16_t)n, D, (uint16_t)m, at, zk, Q, NULL, 0, 0, M, G, NMAX, NULL, NULL)));
            /* order 2: augmented */
            float x2[NMAX], P2[LSLAM_DKF_PACKED(NMAX)], eta2[3], ll2 = 0.0f;
            memcpy(x2, x, sizeof(x));
            memcpy(P2, P, sizeof(P));
            for (int q = 0; q < E; q++)
                for (int i = 0; i <= n + q; i++) LSLAM_DKF(P2, NMAX, i, n + q) = 0.0f;
            for (int q = 0; q < E; q++) {
                for (int c = 0; c < D; c++) LSLAM_DKF(P2, NMAX, c, n + q) = Cpe[E * c + q];
                for (int t = q; t < E; t++) LSLAM_DKF(P2, NMAX, n + q, n + t) = Se[E * q + t];
                x2[n + q] = 0.0f;
            }
            /* in passes of random sizes (a landmark may be in one pass twice), eta drawn in the
             * last one (on odd trials in a pass of its own) */
            lslam_rng_seed(&r1, (uint64_t)(trial + 1));
            for (int k = 0; k < m || (trial % 2 == 1 && k == m);) {
                int b = 1 + (int)(lslam_rng_uniform(&r) * (lslam_dkf_batch_max(D) - 0.01));
                if (b > m - k) b = m - k;
                const int last = k + b == m && (trial % 2 == 0 || b == 0);
                /* the first pass reads the deviation's rows as just appended (on trials 0, 1 mod 4) */
                ll2 += lslam_dkf_update_batch(x2, P2, NMAX, (uint16_t)N, D, b, &at[k], &z[D * k], &Q[nq * k], &J[D * E * k], E,
                                              k == 0 && trial % 4 < 2, M, G, NMAX,
                                              last ? &r1 : NULL, last ? eta2 : NULL);
                k += b;
                if (last) break;
            }
            assert_true(fabs(ll1 - ll) < 2e-3 * (1 + fabs(ll)));
            assert_true(fabs(ll2 - ll) < 2e-3 * (1 + fabs(ll)));
            /* the double posterior conditioned on the drawn eta (the stacked order's) */
            for (int q = 0; q < E; q++) {
                assert_true(fabs(eta1[q] - eta2[q]) < 2e-3 * (1 + fabs(eta1[q])));
                const int e = n + q;
                const double v = Pst[e * N + e];
                if (!(v > 1e-12)) continue;
                const double rr = (eta1[q] - post[e]) / v;
                double col_d[NMAX];
                for (int i = 0; i < N; i++) col_d[i] = Pst[e * N + i];
                for (int i = 0; i < N; i++) {
                    post[i] += col_d[i] * rr;
                    for (int j = 0; j < N; j++) Pst[i * N + j] -= col_d[i] * col_d[j] / v;
                }
            }
            for (int i = 0; i < n; i++) {
                const double si = sqrt(S[i * N + i]);
                const double e1 = fabs(x1[i] - post[i]) / si, e2 = fabs(x2[i] - post[i]) / si;
                worst = fmax(worst, fmax(e1, e2));
                assert_true(e1 < 2e-4 && e2 < 2e-4);
                for (int j = 0; j < n; j++) {
                    const double sc = si * sqrt(S[j * N + j]);
                    const double f1 = fabs(lslam_dkf_get(P1, NMAX, (uint32_t)i, (uint32_t)j) - Pst[i * N + j]) / sc,
                                 f2 = fabs(lslam_dkf_get(P2, NMAX, (uint32_t)i, (uint32_t)j) - Pst[i * N + j]) / sc;
                    worst = fmax(worst, fmax(f1, f2));
                    assert_true(f1 < 2e-4 && f2 < 2e-4);
                }
            }
        }
    }
    print_message("  worst difference from the double posterior: %.2e of a prior standard deviation\n", worst);
}

/* A pass of b updates (densekf.h lslam_dkf_update_batch: each gain from the covariance the
 * earlier ones leave, formed from their pending corrections, the triangle updated once) is the b
 * single updates in turn: D = 2 and 3, without and with E = D extra states, every pass size up to
 * lslam_dkf_batch_max(D), a landmark twice in one pass; the log-likelihoods sum alike. When the last
 * one's innovation covariance is not positive definite the pass returns NAN with exactly the ones
 * before it applied (as in turn). The unused columns past the state (the rows run on to whole
 * vectors) are left exactly as they were, whatever the workspaces held before. */
static void a_pass_of_updates_is_the_updates_in_turn(void **state)
{
    (void)state;
    enum { K = 6, NMAX = 3 + 3 * K + 3, BM = LSLAM_DKF_PASS_ROWS };
    lslam_rng_t r;
    lslam_rng_seed(&r, 77);
    double worst = 0;
    int nan_checked = 0;
    for (int D = 2; D <= 3; D++) {
        const int nq = D == 2 ? 3 : 6;
        for (int E = 0; E <= D; E += D) {
            const int N = D + D * K + E;
            for (int trial = 0; trial < 40; trial++) {
                /* a random SPD covariance A A^T / N + 0.05 I and a random mean */
                double A[NMAX * NMAX];
                for (int i = 0; i < N * N; i++) A[i] = lslam_rng_uniform(&r) - 0.5;
                float x0[NMAX], P0[LSLAM_DKF_PACKED(NMAX)];
                for (int i = 0; i < N; i++) {
                    x0[i] = (float)(4.0 * (lslam_rng_uniform(&r) - 0.5));
                    for (int j = i; j < N; j++) {
                        double v = i == j ? 0.05 : 0.0;
                        for (int k = 0; k < N; k++) v += A[i * N + k] * A[j * N + k] / N;
                        LSLAM_DKF(P0, NMAX, i, j) = (float)v;
                    }
                    for (int j = N; j < NMAX; j++) LSLAM_DKF(P0, NMAX, i, j) = 7.0f; /* unused columns */
                }
                const int b = 1 + trial % lslam_dkf_batch_max(D);
                uint16_t at[BM];
                float z[3 * BM], Q[6 * BM], J[9 * BM];
                for (int k = 0; k < b; k++) {
                    at[k] = (uint16_t)(D + D * (k == 1 && trial % 3 == 0 ? (at[0] - D) / D : (int)(lslam_rng_uniform(&r) * (K - 0.01))));
                    for (int c = 0; c < D; c++) z[D * k + c] = x0[at[k] + c] - x0[c] + (float)(lslam_rng_uniform(&r) - 0.5);
                    for (int q = 0; q < D * E; q++) J[D * E * k + q] = 2.0f * (lslam_rng_uniform(&r) - 0.5f);
                    for (int q = 0; q < nq; q++) Q[nq * k + q] = 0.0f;
                    for (int c = 0; c < D; c++) Q[nq * k + lslam_sym_index(D, c, c)] = 0.02f + 0.1f * lslam_rng_uniform(&r);
                }
                float M[(LSLAM_DKF_PASS_ROWS + 3) * NMAX], G[(LSLAM_DKF_PASS_ROWS + 3) * NMAX]; /* the filters' sizes */
                float x1[NMAX], P1[LSLAM_DKF_PACKED(NMAX)], x2[NMAX], P2[LSLAM_DKF_PACKED(NMAX)];
                memcpy(x1, x0, sizeof(x0));
                memcpy(P1, P0, sizeof(P0));
                memcpy(x2, x0, sizeof(x0));
                memcpy(P2, P0, sizeof(P0));
                const float *Jp = E > 0 ? J : NULL;
                for (size_t i = 0; i < sizeof(M) / sizeof(M[0]); i++) M[i] = 1e30f; /* stale workspace */
                const float ll1 = lslam_dkf_update_batch(x1, P1, NMAX, (uint16_t)N, D, b, at, z, Q, Jp, E, 0, M, G, NMAX, NULL, NULL);
                /* the rows run on past N to whole vectors: the unused columns take - 0 only */
                for (int i = 0; i < N; i++)
                    for (int j = N; j < NMAX; j++) assert_true(LSLAM_DKF(P1, NMAX, i, j) == 7.0f);
                float ll2 = 0.0f;
                for (int k = 0; k < b; k++) {
                    ll2 += lslam_dkf_update(x2, P2, NMAX, (uint16_t)N, D, at[k], &z[D * k], &Q[nq * k], E > 0 ? &J[D * E * k] : NULL, E, M, G, NMAX);
                }
                assert_false(isnan(ll1));
                assert_true(fabs(ll1 - ll2) < 1e-4 * (1 + fabs(ll2)));
                for (int i = 0; i < N; i++) {
                    const double si = sqrt(LSLAM_DKF(P0, NMAX, i, i));
                    const double ex = fabs(x1[i] - x2[i]) / si;
                    assert_true(ex < 1e-4);
                    worst = fmax(worst, ex);
                    for (int j = i; j < N; j++) {
                        const double sj = sqrt(LSLAM_DKF(P0, NMAX, j, j));
                        const double ep = fabs(LSLAM_DKF(P1, NMAX, i, j) - LSLAM_DKF(P2, NMAX, i, j)) / (si * sj);
                        assert_true(ep < 1e-4);
                        worst = fmax(worst, ep);
                    }
                }
                /* the last one's noise so negative that its S is not positive definite */
                if (b >= 2) {
                    memcpy(x1, x0, sizeof(x0));
                    memcpy(P1, P0, sizeof(P0));
                    memcpy(x2, x0, sizeof(x0));
                    memcpy(P2, P0, sizeof(P0));
                    for (int c = 0; c < D; c++) Q[nq * (b - 1) + lslam_sym_index(D, c, c)] = -1e3f;
                    assert_true(isnan(lslam_dkf_update_batch(x1, P1, NMAX, (uint16_t)N, D, b, at, z, Q, Jp, E, 0, M, G, NMAX, NULL, NULL)));
                    for (int k = 0; k < b - 1; k++) {
                        lslam_dkf_update(x2, P2, NMAX, (uint16_t)N, D, at[k], &z[D * k], &Q[nq * k], E > 0 ? &J[D * E * k] : NULL, E, M, G, NMAX);
                    }
                    for (int i = 0; i < N; i++) {
                        const double si = sqrt(LSLAM_DKF(P0, NMAX, i, i));
                        assert_true(fabs(x1[i] - x2[i]) / si < 1e-4);
                        for (int j = i; j < N; j++) {
                            const double sj = sqrt(LSLAM_DKF(P0, NMAX, j, j));
                            assert_true(fabs(LSLAM_DKF(P1, NMAX, i, j) - LSLAM_DKF(P2, NMAX, i, j)) / (si * sj) < 1e-4);
                        }
                    }
                    nan_checked++;
                }
            }
        }
    }
    assert_true(nan_checked >= 4 * (lslam_dkf_batch_max(2) >= 2));
    print_message("  worst difference from the updates in turn: %.2e of a prior standard deviation\n", worst);
}

/* the inverse of the n x n A (double, row-major; n <= 3) by Gauss-Jordan */
static void inv_small(const double *A0, int n, double *Ai)
{
    double A[9];
    memcpy(A, A0, (size_t)(n * n) * sizeof(double));
    for (int i = 0; i < n * n; i++) Ai[i] = (i % (n + 1)) == 0 ? 1.0 : 0.0;
    for (int c = 0; c < n; c++) {
        const double pv = A[c * n + c];
        for (int j = 0; j < n; j++) {
            A[c * n + j] /= pv;
            Ai[c * n + j] /= pv;
        }
        for (int i = 0; i < n; i++) {
            if (i == c) continue;
            const double f = A[i * n + c];
            for (int j = 0; j < n; j++) {
                A[i * n + j] -= f * A[c * n + j];
                Ai[i * n + j] -= f * Ai[c * n + j];
            }
        }
    }
}

/* Association at a drawn robot position (densekf.h), D = 2 and 3, on random joint covariances
 * of [p, theta_a]: the draw has P_pp's covariance and zero mean (20 000 draws), w is P_pp^-1 dp
 * and Pi the inverse; the shift and covariance given the robot are the double conditional
 * Gaussian's (theta_a - p given p = pbar + dp: mean shifted by C Ppp^-1 dp - dp, covariance
 * Paa - C Ppp^-1 C^T), with a part of z correlated with the robot only added to C on odd trials;
 * a P_pp that is not positive definite draws nothing and takes no normal, one whose inverse
 * overflows draws nothing either */
static void the_landmark_given_the_drawn_robot_is_the_conditional(void **state)
{
    (void)state;
    lslam_rng_t r;
    lslam_rng_seed(&r, 4242);
    double worst = 0;
    for (int D = 2; D <= 3; D++) {
        const int n = 2 * D, st = 2 * D;
        for (int trial = 0; trial < 40; trial++) {
            double Lf[36] = {0}, J[36] = {0};
            for (int i = 0; i < n; i++)
                for (int j = 0; j <= i; j++)
                    Lf[i * n + j] = i == j ? 0.2 + lslam_rng_uniform(&r) : 2.0 * lslam_rng_uniform(&r) - 1.0;
            float Pf[36], P[21];
            for (int i = 0; i < n; i++)
                for (int j = 0; j < n; j++) {
                    for (int k = 0; k < n; k++) J[i * n + j] += Lf[i * n + k] * Lf[j * n + k];
                    Pf[i * st + j] = (float)J[i * n + j];
                }
            pack_upper(Pf, n, st, st, P);
            double Ppp[9], Ppi[9], C[9];
            for (int c = 0; c < D; c++)
                for (int d = 0; d < D; d++) {
                    Ppp[c * D + d] = J[c * n + d];
                    C[c * D + d] = J[(D + c) * n + d];
                }
            inv_small(Ppp, D, Ppi);
            /* the conditional at a chosen dp */
            float dp[3], w[3], Pi[9], shift[3], cov[6];
            for (int c = 0; c < D; c++) dp[c] = 2.0f * lslam_rng_uniform(&r) - 1.0f;
            for (int c = 0; c < D; c++) {
                w[c] = 0.0f;
                for (int d = 0; d < D; d++) {
                    Pi[c * D + d] = (float)Ppi[c * D + d];
                    w[c] += (float)(Ppi[c * D + d] * dp[d]);
                }
            }
            /* odd trials: a part of z correlated with the robot only (a proposal's deviation),
             * Cov(X, p) = Cx, added to the block's */
            float Cx[9] = {0};
            if (trial % 2 == 1) {
                for (int q = 0; q < D * D; q++) {
                    Cx[q] = 0.3f * (2.0f * lslam_rng_uniform(&r) - 1.0f);
                    C[q] += Cx[q];
                }
            }
            lslam_dkf_given_robot(P, (uint16_t)st, D, (uint16_t)D, trial % 2 == 1 ? Cx : NULL, dp, w, Pi, shift, cov);
            for (int c = 0; c < D; c++) {
                double m = dp[c];
                for (int d = 0; d < D; d++)
                    for (int e = 0; e < D; e++) m -= C[c * D + d] * Ppi[d * D + e] * dp[e];
                const double e1 = fabs(shift[c] - m) / sqrt(J[(D + c) * n + D + c]);
                worst = fmax(worst, e1);
                assert_true(e1 < 1e-4);
                for (int d = c; d < D; d++) {
                    double v = J[(D + c) * n + D + d];
                    for (int e = 0; e < D; e++)
                        for (int g = 0; g < D; g++) v -= C[c * D + e] * Ppi[e * D + g] * C[d * D + g];
                    const double e2 = fabs(cov[lslam_sym_index(D, c, d)] - v) / sqrt(J[(D + c) * n + D + c] * J[(D + d) * n + D + d]);
                    worst = fmax(worst, e2);
                    assert_true(e2 < 1e-4);
                }
            }
            /* the draws */
            if (trial >= 4) continue;
            enum { M = 20000 };
            double sum[3] = {0}, sum2[9] = {0};
            for (int t = 0; t < M; t++) {
                assert_int_equal(lslam_dkf_draw_robot(P, (uint16_t)st, D, &r, dp, w, Pi), 0);
                for (int c = 0; c < D; c++) {
                    double wc = 0;
                    for (int d = 0; d < D; d++) {
                        assert_true(fabs(Pi[c * D + d] - Ppi[c * D + d]) < 1e-4 * (1.0 + fabs(Ppi[c * D + d])));
                        wc += Ppi[c * D + d] * dp[d];
                    }
                    assert_true(fabs(w[c] - wc) < 1e-3 * (1.0 + fabs(wc)));
                    sum[c] += dp[c];
                    for (int d = 0; d < D; d++) sum2[c * D + d] += (double)dp[c] * dp[d];
                }
            }
            for (int c = 0; c < D; c++) {
                const double sc = sqrt(Ppp[c * D + c]);
                assert_true(fabs(sum[c] / M) < 4.0 * sc / sqrt((double)M));
                for (int d = 0; d < D; d++) {
                    const double e = fabs(sum2[c * D + d] / M - Ppp[c * D + d]) / (sc * sqrt(Ppp[d * D + d]));
                    assert_true(e < 0.04); /* 4 sd of a sample covariance of 20 000 (<= sqrt(2 / M)) */
                }
            }
        }
        /* a determinant that underflows (a variance of 1e-20 m^2 per axis): refused */
        float T[21] = {0};
        for (int c = 0; c < D; c++) LSLAM_DKF(T, (uint16_t)st, c, c) = 1e-20f;
        float dq[3], wq[3], Pq[9];
        assert_int_equal(lslam_dkf_draw_robot(T, (uint16_t)st, D, &r, dq, wq, Pq), -1);
        /* not positive definite: nothing drawn, no normal taken */
        float Z[21] = {0};
        Z[0] = 1.0f; /* (0, 0); the rest of P_pp 0: singular */
        float dp[3] = {7.0f, 7.0f, 7.0f}, w[3], Pi[9];
        const lslam_rng_t before = r;
        assert_int_equal(lslam_dkf_draw_robot(Z, (uint16_t)st, D, &r, dp, w, Pi), -1);
        assert_memory_equal(&r, &before, sizeof(r));
        assert_true(dp[0] == 7.0f && dp[1] == 7.0f);
    }
    print_message("  worst difference from the double conditional: %.2e of a standard deviation\n", worst);
}

/* the active set's covariance-intersection re-entry (active.h), D = 2 and 3: the frozen landmark's
 * block appended as P_l + Pdep w / (1 - w) (split CI: P_ind + P_dep / (1 - w)), or P_l / (1 - w)
 * (plain CI), uncorrelated with the active state, whose covariance is divided by w; w the weight
 * the intersection chose, in [w_min, w_max]; exact (no scaling) for a landmark with Pdep = 0 */
typedef struct {
    float m[3];
    float P[6];
    float Pdep[6];
    uint32_t last_seen;
    uint16_t slot;
} test_rec_t;

static void reentry_appends_the_intersection(void **state)
{
    (void)state;
    static const lslam_lm_layout_t lay = {sizeof(test_rec_t), offsetof(test_rec_t, m), offsetof(test_rec_t, P),
                                          offsetof(test_rec_t, Pdep), offsetof(test_rec_t, last_seen),
                                          offsetof(test_rec_t, slot)};
    for (int D = 2; D <= 3; D++) {
        for (int split = 0; split <= 1; split++) {
            for (int known = 0; known <= 1; known++) {
                enum { ST = 12 };
                float x[ST] = {0};
                float P[LSLAM_DKF_PACKED(ST)];
                memset(P, 0, sizeof(P));
                /* an active state of n = 2 D (the robot and one landmark), correlated */
                const int n = 2 * D;
                for (int i = 0; i < n; i++) {
                    x[i] = 0.1f * (float)(i + 1);
                    for (int j = i; j < n; j++) {
                        LSLAM_DKF(P, ST, i, j) = i == j ? 0.5f + 0.1f * (float)i : (j == i + D ? 0.2f : 0.03f);
                    }
                }
                uint16_t n_active = 1, slot_lm[4] = {0};
                test_rec_t rec[2];
                memset(rec, 0, sizeof(rec));
                rec[0].slot = 0;
                const int nq = D == 2 ? 3 : 6;
                const float Pl2[3] = {0.3f, 0.05f, 0.4f}, Pl3[6] = {0.3f, 0.05f, 0.02f, 0.4f, -0.03f, 0.35f};
                const float Pd2[3] = {0.1f, 0.02f, 0.15f}, Pd3[6] = {0.1f, 0.02f, 0.01f, 0.15f, -0.01f, 0.12f};
                for (int q = 0; q < nq; q++) {
                    rec[1].P[q] = D == 2 ? Pl2[q] : Pl3[q];
                    rec[1].Pdep[q] = known ? 0.0f : (D == 2 ? Pd2[q] : Pd3[q]);
                }
                rec[1].m[0] = 3.0f;
                rec[1].slot = LSLAM_NONE;
                uint32_t frozen = 0, reentered = 0;
                const lslam_aset_t s = {x, P, ST, &n_active, slot_lm, (unsigned char *)rec, &lay, &frozen, &reentered};
                float P0[LSLAM_DKF_PACKED(ST)];
                memcpy(P0, P, sizeof(P));
                const float Q3[6] = {0.01f, 0.0f, 0.0f, 0.01f, 0.0f, 0.01f};
                float w = 0.0f;
                const int r = lslam_aset_reenter(&s, D, 1, Q3, 4, 7, 1, NULL, split, 0.05f, 0.95f, &w);
                const int exact = split && known; /* Pdep = 0: independent of the active state */
                assert_int_equal(r, exact ? 0 : 1);
                assert_int_equal(n_active, 2);
                assert_int_equal(rec[1].slot, 1);
                assert_int_equal(reentered, 1);
                const float ww = exact ? 1.0f : w;
                assert_true(ww >= 0.05f && ww <= 1.0f);
                for (int i = 0; i < n; i++) { /* the active state divided by w */
                    for (int j = i; j < n; j++) {
                        assert_float_equal(LSLAM_DKF(P, ST, i, j), LSLAM_DKF(P0, ST, i, j) / ww, 1e-5f);
                    }
                }
                const float *dep = split ? rec[1].Pdep : rec[1].P;
                const float iv = exact ? 0.0f : w / (1.0f - w);
                for (int c = 0; c < D; c++) {
                    assert_float_equal(x[n + c], rec[1].m[c], 0.0f);
                    for (int d = c; d < D; d++) {
                        const int q = lslam_sym_index(D, c, d);
                        assert_float_equal(LSLAM_DKF(P, ST, n + c, n + d), rec[1].P[q] + dep[q] * iv, 1e-6f);
                    }
                    for (int i = 0; i < n; i++) {
                        assert_float_equal(LSLAM_DKF(P, ST, i, n + c), 0.0f, 0.0f); /* uncorrelated */
                    }
                }
            }
        }
    }
}

/* the proposal's deviation drawn component by component from its conditionals: the draws of a
 * strongly correlated 3 x 3 Gaussian (correlations 0.58 to 0.71, variances 100 x apart) have its
 * mean and covariance - every entry within 0.04 as a correlation over 40 000 draws (sampling
 * error about 0.007), so a conditional mean or covariance taken wrong shows */
static void eta_draw_has_the_joint_covariance(void **state)
{
    (void)state;
    const float S0[9] = {4e-4f, 1.2e-3f, 6e-5f, 1.2e-3f, 9e-3f, 5.4e-4f, 6e-5f, 5.4e-4f, 1e-4f};
    const float m0[3] = {0.01f, -0.02f, 0.005f};
    lslam_rng_t rng;
    lslam_rng_seed(&rng, 11);
    enum { N = 40000 };
    double m[3] = {0, 0, 0}, C[3][3] = {{0}};
    for (int s = 0; s < N; s++) {
        float Sig[9], mu[3], eta[3];
        memcpy(Sig, S0, sizeof(Sig));
        memcpy(mu, m0, sizeof(mu));
        lslam_dkf_eta_draw(3, mu, Sig, &rng, eta);
        for (int a = 0; a < 3; a++) {
            m[a] += (double)eta[a] / N;
            for (int b = 0; b < 3; b++) C[a][b] += ((double)eta[a] - m0[a]) * ((double)eta[b] - m0[b]) / N;
        }
    }
    for (int a = 0; a < 3; a++) {
        assert_true(fabs(m[a] - m0[a]) < 4.0 * sqrt(S0[4 * a] / N));
        for (int b = 0; b < 3; b++) {
            const double sc = sqrt((double)S0[4 * a] * S0[4 * b]);
            assert_true(fabs(C[a][b] - S0[3 * a + b]) / sc < 0.04);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(eta_draw_has_the_joint_covariance),
        cmocka_unit_test(reentry_appends_the_intersection),
        cmocka_unit_test(repair_bounds_the_correlation),
        cmocka_unit_test(covariance_intersection_bounds_the_joint),
        cmocka_unit_test(both_orders_of_the_proposal_are_the_posterior),
        cmocka_unit_test(a_pass_of_updates_is_the_updates_in_turn),
        cmocka_unit_test(the_landmark_given_the_drawn_robot_is_the_conditional),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
