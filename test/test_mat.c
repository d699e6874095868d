/* The core's small matrix algebra (src/mat.h) against closed forms computed here in double:
 * 2x2 inverse, quadratic form, sandwich and log-likelihood, the 3x3 Cholesky factor, the 2x3 and
 * 3x3 sandwiches, the 3x3 inverse and log-likelihood. The dense filters' algebra (densekf.h and
 * its neighbours) is test_densekf's. Random symmetric positive definite matrices come from random
 * factors, so every entry (and every sign of the off-diagonal) is exercised. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <math.h>
#include <string.h>

#include "lslam/rng.h"
#include "mat.h"

static double rel(double a, double b)
{
    return fabs(a - b) / (fabs(b) + 1e-6);
}

/* a random 2x2 SPD matrix {a, b, c} and a random vector */
static void random_sym2(lslam_rng_t *r, float S[3])
{
    const float l00 = 0.2f + lslam_rng_uniform(r), l10 = 2.0f * lslam_rng_uniform(r) - 1.0f;
    const float l11 = 0.2f + lslam_rng_uniform(r);
    S[0] = l00 * l00;
    S[1] = l00 * l10;
    S[2] = l10 * l10 + l11 * l11;
}

static void sym2_closed_forms(void **state)
{
    (void)state;
    lslam_rng_t r;
    lslam_rng_seed(&r, 3);
    int negative_offdiag = 0;
    for (int trial = 0; trial < 500; trial++) {
        float S[3], Si[3];
        random_sym2(&r, S);
        negative_offdiag += S[1] < 0.0f;
        const double det = (double)S[0] * S[2] - (double)S[1] * S[1];
        assert_true(rel(sym2_inv(S, Si), det) < 1e-4);
        /* S Si = I */
        const double i00 = (double)S[0] * Si[0] + (double)S[1] * Si[1];
        const double i01 = (double)S[0] * Si[1] + (double)S[1] * Si[2];
        const double i10 = (double)S[1] * Si[0] + (double)S[2] * Si[1];
        const double i11 = (double)S[1] * Si[1] + (double)S[2] * Si[2];
        assert_true(fabs(i00 - 1) < 1e-4 && fabs(i01) < 1e-4 && fabs(i10) < 1e-4 && fabs(i11 - 1) < 1e-4);
        const float y0 = 2.0f * lslam_rng_uniform(&r) - 1.0f, y1 = 2.0f * lslam_rng_uniform(&r) - 1.0f;
        const double q = (double)y0 * (Si[0] * (double)y0 + Si[1] * (double)y1) +
                         (double)y1 * (Si[1] * (double)y0 + Si[2] * (double)y1);
        assert_true(fabs(sym2_quad(Si, y0, y1) - q) < 1e-4 * (fabs(q) + 1));
        /* A S A^T for a general (not symmetric) A */
        float A[4];
        for (int i = 0; i < 4; i++) A[i] = 2.0f * lslam_rng_uniform(&r) - 1.0f;
        float out[3];
        sym2_sandwich(A, S, out);
        const double Sd[2][2] = {{S[0], S[1]}, {S[1], S[2]}};
        const double Ad[2][2] = {{A[0], A[1]}, {A[2], A[3]}};
        double E[2][2] = {{0}};
        for (int i = 0; i < 2; i++)
            for (int j = 0; j < 2; j++)
                for (int a = 0; a < 2; a++)
                    for (int b = 0; b < 2; b++) E[i][j] += Ad[i][a] * Sd[a][b] * Ad[j][b];
        assert_true(fabs(out[0] - E[0][0]) < 1e-5 && fabs(out[1] - E[0][1]) < 1e-5 && fabs(out[2] - E[1][1]) < 1e-5);
    }
    assert_true(negative_offdiag > 100);
    /* not positive definite: refused with Si zeroed */
    const float bad[3] = {1.0f, 2.0f, 1.0f};
    float Si[3];
    assert_false(sym2_inv(bad, Si) > 0.0f);
    assert_true(Si[0] == 0.0f && Si[1] == 0.0f && Si[2] == 0.0f);
    const float negdef[3] = {-1.0f, 0.0f, -1.0f};
    assert_false(sym2_inv(negdef, Si) > 0.0f);
}

static void gauss_ll_is_the_normal_density(void **state)
{
    (void)state;
    lslam_rng_t r;
    lslam_rng_seed(&r, 4);
    for (int trial = 0; trial < 200; trial++) {
        float S[3];
        random_sym2(&r, S);
        const float y0 = 3.0f * lslam_rng_normal(&r), y1 = 3.0f * lslam_rng_normal(&r);
        float d2 = -1, ll = 0;
        assert_int_equal(gauss2_eval(S, y0, y1, &d2, &ll), 0);
        const double det = (double)S[0] * S[2] - (double)S[1] * S[1];
        const double q = ((double)S[2] * y0 * y0 - 2.0 * S[1] * y0 * y1 + (double)S[0] * y1 * y1) / det;
        const double expect = -0.5 * q - log(2.0 * M_PI) - 0.5 * log(det);
        assert_true(fabs(d2 - q) < 1e-3 * (q + 1));
        assert_true(fabs(ll - expect) < 1e-3 * (fabs(expect) + 1));
    }
    float d2 = 7, ll = 7;
    const float bad[3] = {1.0f, 1.0f, 1.0f};
    assert_int_equal(gauss2_eval(bad, 1.0f, 1.0f, &d2, &ll), -1);
    assert_true(d2 == 7 && ll == 7); /* untouched */
}

static void random_sym3(lslam_rng_t *r, float S[6], double P[3][3])
{
    double L[3][3] = {{0}};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j <= i; j++) L[i][j] = i == j ? 0.3 + lslam_rng_uniform(r) : 2.0 * lslam_rng_uniform(r) - 1.0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            P[i][j] = 0;
            for (int k = 0; k < 3; k++) P[i][j] += L[i][k] * L[j][k];
        }
    const float s[6] = {(float)P[0][0], (float)P[0][1], (float)P[0][2], (float)P[1][1], (float)P[1][2], (float)P[2][2]};
    for (int i = 0; i < 6; i++) S[i] = s[i];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) P[i][j] = (i <= j) ? S[i == 0 ? j : (i == 1 ? 2 + j : 5)] : P[j][i];
}

/* the least eigenvalue of a symmetric 3x3, by cyclic Jacobi rotations in double */
static double min_eig3(const double A0[3][3])
{
    double A[3][3];
    memcpy(A, A0, sizeof(A));
    for (int sweep = 0; sweep < 50; sweep++)
        for (int p = 0; p < 2; p++)
            for (int q = p + 1; q < 3; q++) {
                if (fabs(A[p][q]) < 1e-300) continue;
                const double th = 0.5 * atan2(2.0 * A[p][q], A[q][q] - A[p][p]);
                const double c = cos(th), s = sin(th);
                for (int k = 0; k < 3; k++) { /* A = J^T A J */
                    const double akp = A[k][p], akq = A[k][q];
                    A[k][p] = c * akp - s * akq;
                    A[k][q] = s * akp + c * akq;
                }
                for (int k = 0; k < 3; k++) {
                    const double apk = A[p][k], aqk = A[q][k];
                    A[p][k] = c * apk - s * aqk;
                    A[q][k] = s * apk + c * aqk;
                }
            }
    return fmin(A[0][0], fmin(A[1][1], A[2][2]));
}

/* sym3_eig_at_least(S, s2) says whether every eigenvalue is >= s2: against Jacobi's eigenvalues
 * 1 % either side, and the semidefinite cases the leading minors alone get wrong */
static void sym3_least_eigenvalue_bound(void **state)
{
    (void)state;
    lslam_rng_t r;
    lslam_rng_seed(&r, 11);
    int tried = 0;
    for (int it = 0; it < 2000; it++) {
        float S[6];
        double P[3][3];
        random_sym3(&r, S, P);
        const double lo = min_eig3(P);
        const double tr = P[0][0] + P[1][1] + P[2][2];
        if (lo < 0.01 * tr) continue; /* the minors in float: a 1 % margin needs some conditioning */
        tried++;
        assert_int_equal(sym3_eig_at_least(S, (float)(0.99 * lo)), 1);
        assert_int_equal(sym3_eig_at_least(S, (float)(1.01 * lo)), 0);
    }
    assert_true(tried > 500);
    /* S - s2 I = diag(0, -1, 1): its leading minors are all >= 0, it is not semidefinite */
    const float D[6] = {2.0f, 0.0f, 0.0f, 1.0f, 0.0f, 3.0f};
    assert_int_equal(sym3_eig_at_least(D, 2.0f), 0);
    assert_int_equal(sym3_eig_at_least(D, 1.0f), 1); /* the bound itself is in */
    /* the same with the zero pivot's partner off the diagonal: eigenvalues 2 +- 1 in y-z */
    const float E[6] = {1.0f, 0.0f, 0.0f, 2.0f, 1.0f, 2.0f};
    assert_int_equal(sym3_eig_at_least(E, 1.0f), 1);
    assert_int_equal(sym3_eig_at_least(E, 1.001f), 0);
    const float N[6] = {1.0f, 0.0f, 0.0f, NAN, 0.0f, 1.0f};
    assert_int_equal(sym3_eig_at_least(N, 0.0f), 0);
}

static void sym3_cholesky_reconstructs(void **state)
{
    (void)state;
    lslam_rng_t r;
    lslam_rng_seed(&r, 5);
    for (int trial = 0; trial < 300; trial++) {
        float S[6];
        double P[3][3];
        random_sym3(&r, S, P);
        float L[6];
        const float e = 1e-3f;
        sym3_chol_jitter(S, e, L);
        const double Lm[3][3] = {{L[0], 0, 0}, {L[1], L[2], 0}, {L[3], L[4], L[5]}};
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                double v = 0;
                for (int k = 0; k < 3; k++) v += Lm[i][k] * Lm[j][k];
                /* the jitter is added on the diagonal of the pivots: within e of S */
                assert_true(fabs(v - P[i][j]) < 4.0 * e + 1e-4);
            }
    }
    /* singular (rank one): still a finite factor */
    const float S1[6] = {1, 1, 1, 1, 1, 1};
    float L[6];
    sym3_chol_jitter(S1, 1e-9f, L);
    for (int i = 0; i < 6; i++) assert_true(isfinite(L[i]));
}

static void sym3_sandwich_closed_form(void **state)
{
    (void)state;
    lslam_rng_t r;
    lslam_rng_seed(&r, 6);
    for (int trial = 0; trial < 300; trial++) {
        float S[6];
        double P[3][3];
        random_sym3(&r, S, P);
        float H[6];
        for (int i = 0; i < 6; i++) H[i] = 2.0f * lslam_rng_uniform(&r) - 1.0f;
        float out[3] = {0.5f, -0.25f, 2.0f}; /* accumulated onto */
        sym3_sandwich23_add(H, S, out);
        double E[2][2] = {{0}};
        for (int i = 0; i < 2; i++)
            for (int j = 0; j < 2; j++)
                for (int a = 0; a < 3; a++)
                    for (int b = 0; b < 3; b++) E[i][j] += H[3 * i + a] * P[a][b] * H[3 * j + b];
        assert_true(fabs(out[0] - (0.5 + E[0][0])) < 1e-4);
        assert_true(fabs(out[1] - (-0.25 + E[0][1])) < 1e-4);
        assert_true(fabs(out[2] - (2.0 + E[1][1])) < 1e-4);
    }
}

/* the 3x3 helpers of the 3-D models: sandwich with a general A, inverse, log-likelihood */
static void sym3_inverse_sandwich_and_density(void **state)
{
    (void)state;
    lslam_rng_t r;
    lslam_rng_seed(&r, 7);
    for (int trial = 0; trial < 300; trial++) {
        float S[6];
        double P[3][3];
        random_sym3(&r, S, P);
        float Si[6];
        const float det = sym3_inv(S, Si);
        double detd = P[0][0] * (P[1][1] * P[2][2] - P[1][2] * P[2][1]) - P[0][1] * (P[1][0] * P[2][2] - P[1][2] * P[2][0]) +
                      P[0][2] * (P[1][0] * P[2][1] - P[1][1] * P[2][0]);
        assert_true(fabs(det - detd) < 1e-4 * fabs(detd) + 1e-7);
        float Pi[3][3];
        sym3_unpack(Si, Pi);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                double v = 0;
                for (int k = 0; k < 3; k++) v += P[i][k] * Pi[k][j];
                assert_true(fabs(v - (i == j)) < 1e-3);
            }
        float A[9];
        for (int i = 0; i < 9; i++) A[i] = 2.0f * lslam_rng_uniform(&r) - 1.0f;
        float out[6];
        sym3_sandwich(A, S, out);
        const int idx[6][2] = {{0, 0}, {0, 1}, {0, 2}, {1, 1}, {1, 2}, {2, 2}};
        for (int e = 0; e < 6; e++) {
            double v = 0;
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++) v += A[3 * idx[e][0] + a] * P[a][b] * A[3 * idx[e][1] + b];
            assert_true(fabs(out[e] - v) < 1e-4 * (1 + fabs(v)));
        }
        const float y[3] = {lslam_rng_normal(&r), lslam_rng_normal(&r), lslam_rng_normal(&r)};
        float d2, ll;
        assert_int_equal(gauss3_eval(S, y, &d2, &ll), 0);
        double q = 0;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) q += y[i] * Pi[i][j] * y[j];
        const double expect = -0.5 * q - 1.5 * log(2 * M_PI) - 0.5 * log(detd);
        assert_true(fabs(d2 - q) < 1e-3 * (q + 1) && fabs(ll - expect) < 1e-3 * (fabs(expect) + 1));
    }
    const float bad[6] = {1, 2, 0, 1, 0, 1}; /* indefinite */
    float Si[6], d2 = 5, ll = 5;
    const float y[3] = {1, 1, 1};
    assert_false(sym3_inv(bad, Si) > 0.0f);
    assert_int_equal(gauss3_eval(bad, y, &d2, &ll), -1);
    assert_true(d2 == 5 && ll == 5);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(sym2_closed_forms),
        cmocka_unit_test(gauss_ll_is_the_normal_density),
        cmocka_unit_test(sym3_cholesky_reconstructs),
        cmocka_unit_test(sym3_least_eigenvalue_bound),
        cmocka_unit_test(sym3_sandwich_closed_form),
        cmocka_unit_test(sym3_inverse_sandwich_and_density),
    };
    return cmocka_run_group_tests_name("mat", tests, NULL, NULL);
}
