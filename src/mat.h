/* Small fixed-size matrix algebra of the core (internal, not installed): 2x2 and 3x3, symmetric
 * matrices packed by rows of their upper triangle, small inverses and Cholesky factors, and the
 * Gaussian log-likelihood every filter variant ends its evaluation with; for the 3-D models
 * general 3x3 products, the 3x3 sandwich, inverse and log-likelihood. Everything is static
 * inline, float, O(1), no allocation; the 3-D filters use the same module.
 *
 * Packed layouts:
 *   sym2 {a, b, c}             = [[a, b], [b, c]]
 *   sym3 {a, b, c, d, e, f}    = [[a, b, c], [b, d, e], [c, e, f]]
 *   mat2 {m00, m01, m10, m11}  row-major; mat23 (2x3) and mat32 (3x2) row-major too.
 * Tests: test/test_mat.c against closed forms and random round trips. */
#ifndef LSLAM_MAT_H
#define LSLAM_MAT_H

#include <math.h>
#include <stddef.h>

#define LSLAM_PI 3.14159265358979f
#define LSLAM_TWO_PI 6.28318530718f
#define LSLAM_LOG_2PI 1.83787706641f /* log(2 pi) */

/* a kernel inlined wherever it is called, so that its constant arguments (a rank, a dimension)
 * unroll its loops at each call site whatever the compiler's size heuristics say, and a loop
 * over such a constant unrolled whole (up to 16; GCC, Clang) */
#if defined(__GNUC__)
#define LSLAM_KERNEL static inline __attribute__((always_inline))
#define LSLAM_UNROLL _Pragma("GCC unroll 16")
#else
#define LSLAM_KERNEL static inline
#define LSLAM_UNROLL
#endif

/* wrap an angle to (-pi, pi] (the public lslam_wrap) */
static inline float wrap_pi(float a)
{
    if (a > LSLAM_PI || a <= -LSLAM_PI) {
        a = fmodf(a + LSLAM_PI, LSLAM_TWO_PI);
        if (a <= 0.0f) {
            a += LSLAM_TWO_PI;
        }
        a -= LSLAM_PI;
    }
    return a;
}

/* ---- symmetric 2x2 ------------------------------------------------------------------- */
static inline float sym2_det(const float S[3])
{
    return S[0] * S[2] - S[1] * S[1];
}

/* inverse; returns the determinant (<= 0 or NaN: not positive definite, Si set to 0) */
static inline float sym2_inv(const float S[3], float Si[3])
{
    const float d = sym2_det(S);
    if (d > 0.0f && S[0] > 0.0f) {
        const float id = 1.0f / d;
        Si[0] = S[2] * id;
        Si[1] = -S[1] * id;
        Si[2] = S[0] * id;
        return d;
    }
    Si[0] = Si[1] = Si[2] = 0.0f;
    return d > 0.0f ? -d : d; /* S[0] <= 0 with det > 0 is negative definite */
}

/* y^T Si y */
static inline float sym2_quad(const float Si[3], float y0, float y1)
{
    return Si[0] * y0 * y0 + 2.0f * Si[1] * y0 * y1 + Si[2] * y1 * y1;
}

/* 1 when A is symmetric positive definite (and finite) */
static inline int sym2_pd(const float A[3])
{
    return A[0] > 0.0f && A[2] > 0.0f && sym2_det(A) > 0.0f && isfinite(A[1]);
}

/* make a finite sym2 a covariance: diagonal >= 1e-12, |off-diagonal| <= sqrt(a c). Returns 1
 * when it changed A (a caller counts the repair), 0 when A was one already or is not finite
 * (the caller's fault handling sees the non-finite value). */
static inline int sym2_repair(float A[3])
{
    if (!isfinite(A[0]) || !isfinite(A[1]) || !isfinite(A[2])) {
        return 0;
    }
    int fixed = 0;
    if (A[0] < 1e-12f) {
        A[0] = 1e-12f;
        fixed = 1;
    }
    if (A[2] < 1e-12f) {
        A[2] = 1e-12f;
        fixed = 1;
    }
    const float lim = sqrtf(A[0]) * sqrtf(A[2]);
    if (fabsf(A[1]) > lim) {
        A[1] = copysignf(lim, A[1]);
        fixed = 1;
    }
    return fixed;
}

/* out = A S (A 2x2 row-major, S sym2): a general 2x2 */
static inline void mat2_mul_sym2(const float A[4], const float S[3], float out[4])
{
    out[0] = A[0] * S[0] + A[1] * S[1];
    out[1] = A[0] * S[1] + A[1] * S[2];
    out[2] = A[2] * S[0] + A[3] * S[1];
    out[3] = A[2] * S[1] + A[3] * S[2];
}

/* out = A S A^T (A 2x2 row-major, S sym2) */
static inline void sym2_sandwich(const float A[4], const float S[3], float out[3])
{
    float AS[4];
    mat2_mul_sym2(A, S, AS);
    out[0] = AS[0] * A[0] + AS[1] * A[1];
    out[1] = AS[0] * A[2] + AS[1] * A[3];
    out[2] = AS[2] * A[2] + AS[3] * A[3];
}

/* ---- Gaussians ------------------------------------------------------------------------- */
/* log N(y; 0, S) from d2 = y^T S^-1 y and det S (2 dimensions) */
static inline float gauss_ll(float d2, float detS)
{
    return -0.5f * d2 - LSLAM_LOG_2PI - 0.5f * logf(detS);
}

/* the end of every 2-D evaluation: invert S, Mahalanobis^2 of y and the log-likelihood;
 * returns 0, or -1 when S is not positive definite (d2, ll untouched) */
static inline int gauss2_eval(const float S[3], float y0, float y1, float *d2, float *ll)
{
    float Si[3];
    const float det = sym2_inv(S, Si);
    if (!(det > 0.0f)) {
        return -1;
    }
    *d2 = sym2_quad(Si, y0, y1);
    *ll = gauss_ll(*d2, det);
    return 0;
}

/* ---- symmetric 3x3 ------------------------------------------------------------------- */
/* unpack to a full 3x3 */
static inline void sym3_unpack(const float S[6], float P[3][3])
{
    P[0][0] = S[0];
    P[0][1] = S[1];
    P[0][2] = S[2];
    P[1][0] = S[1];
    P[1][1] = S[3];
    P[1][2] = S[4];
    P[2][0] = S[2];
    P[2][1] = S[4];
    P[2][2] = S[5];
}

/* AS = A S for `rows` rows of A (row-major, 3 columns) and S sym3: the first half of a sandwich */
static inline void rows_times_sym3(const float *A, size_t rows, const float S6[6], float AS[][3])
{
    float P[3][3];
    sym3_unpack(S6, P);
    for (size_t r = 0; r < rows; r++) {
        for (size_t c = 0; c < 3u; c++) {
            AS[r][c] = A[3u * r] * P[0][c] + A[3u * r + 1u] * P[1][c] + A[3u * r + 2u] * P[2][c];
        }
    }
}

/* S2 += H P H^T for H 2x3 row-major and P sym3 */
static inline void sym3_sandwich23_add(const float H[6], const float S3[6], float S2[3])
{
    float A[2][3];
    rows_times_sym3(H, 2u, S3, A);
    S2[0] += A[0][0] * H[0] + A[0][1] * H[1] + A[0][2] * H[2];
    S2[1] += A[0][0] * H[3] + A[0][1] * H[4] + A[0][2] * H[5];
    S2[2] += A[1][0] * H[3] + A[1][1] * H[4] + A[1][2] * H[5];
}

/* lower Cholesky factor L {l00, l10, l11, l20, l21, l22} of S + e I (S clamped to be positive
 * semi-definite on the diagonal: a singular covariance still gives a usable factor) */
static inline void sym3_chol_jitter(const float S[6], float e, float L[6])
{
    const float l00 = sqrtf(fmaxf(S[0], 0.0f) + e);
    const float l10 = S[1] / l00;
    const float l20 = S[2] / l00;
    const float l11 = sqrtf(fmaxf(S[3] - l10 * l10, 0.0f) + e);
    const float l21 = (S[4] - l20 * l10) / l11;
    const float l22 = sqrtf(fmaxf(S[5] - l20 * l20 - l21 * l21, 0.0f) + e);
    L[0] = l00;
    L[1] = l10;
    L[2] = l11;
    L[3] = l20;
    L[4] = l21;
    L[5] = l22;
}

/* ---- general 3x3 (row-major) and 3-vectors ------------------------------------------------- */
/* out = A B */
static inline void mat3_mul(const float A[9], const float B[9], float out[9])
{
    for (size_t r = 0; r < 3u; r++) {
        for (size_t c = 0; c < 3u; c++) {
            out[3u * r + c] = A[3u * r] * B[c] + A[3u * r + 1u] * B[3u + c] + A[3u * r + 2u] * B[6u + c];
        }
    }
}

/* out = A v */
static inline void mat3_vec(const float A[9], const float v[3], float out[3])
{
    for (size_t r = 0; r < 3u; r++) {
        out[r] = A[3u * r] * v[0] + A[3u * r + 1u] * v[1] + A[3u * r + 2u] * v[2];
    }
}

/* out = A^T v */
static inline void mat3_tvec(const float A[9], const float v[3], float out[3])
{
    for (size_t c = 0; c < 3u; c++) {
        out[c] = A[c] * v[0] + A[3u + c] * v[1] + A[6u + c] * v[2];
    }
}

/* out = A S A^T for a general A and S sym3 (out sym3) */
static inline void sym3_sandwich(const float A[9], const float S6[6], float out[6])
{
    float AS[3][3];
    rows_times_sym3(A, 3u, S6, AS);
    size_t k = 0;
    for (size_t r = 0; r < 3u; r++) {
        for (size_t c = r; c < 3u; c++) {
            out[k++] = AS[r][0] * A[3u * c] + AS[r][1] * A[3u * c + 1u] + AS[r][2] * A[3u * c + 2u];
        }
    }
}

/* determinant of a sym3 */
static inline float sym3_det(const float S[6])
{
    return S[0] * (S[3] * S[5] - S[4] * S[4]) - S[1] * (S[1] * S[5] - S[4] * S[2]) +
           S[2] * (S[1] * S[4] - S[3] * S[2]);
}

/* 1 when S - s2 I is positive semidefinite, i.e. every eigenvalue of S is at least s2: all seven
 * principal minors of the shifted matrix non-negative (the leading ones alone do not decide
 * semidefiniteness); 0 otherwise and for NaN */
static inline int sym3_eig_at_least(const float S[6], float s2)
{
    const float T[6] = {S[0] - s2, S[1], S[2], S[3] - s2, S[4], S[5] - s2};
    return T[0] >= 0.0f && T[3] >= 0.0f && T[5] >= 0.0f && T[0] * T[3] - T[1] * T[1] >= 0.0f &&
           T[0] * T[5] - T[2] * T[2] >= 0.0f && T[3] * T[5] - T[4] * T[4] >= 0.0f && sym3_det(T) >= 0.0f;
}

/* inverse of a sym3 by cofactors; returns the determinant (<= 0 or NaN: not positive definite
 * as far as this test goes, Si set to 0) */
static inline float sym3_inv(const float S[6], float Si[6])
{
    const float d = sym3_det(S);
    if (d > 0.0f && S[0] > 0.0f && S[0] * S[3] - S[1] * S[1] > 0.0f) {
        const float id = 1.0f / d;
        Si[0] = (S[3] * S[5] - S[4] * S[4]) * id;
        Si[1] = (S[2] * S[4] - S[1] * S[5]) * id;
        Si[2] = (S[1] * S[4] - S[2] * S[3]) * id;
        Si[3] = (S[0] * S[5] - S[2] * S[2]) * id;
        Si[4] = (S[1] * S[2] - S[0] * S[4]) * id;
        Si[5] = (S[0] * S[3] - S[1] * S[1]) * id;
        return d;
    }
    for (size_t i = 0; i < 6u; i++) {
        Si[i] = 0.0f;
    }
    return d > 0.0f ? -d : d;
}

/* y^T Si y for a sym3 Si */
static inline float sym3_quad(const float Si[6], const float y[3])
{
    return Si[0] * y[0] * y[0] + Si[3] * y[1] * y[1] + Si[5] * y[2] * y[2] +
           2.0f * (Si[1] * y[0] * y[1] + Si[2] * y[0] * y[2] + Si[4] * y[1] * y[2]);
}

/* log N(y; 0, S) of a 3-D y from d2 = y^T S^-1 y and det S */
static inline float gauss3_ll(float d2, float detS)
{
    return -0.5f * d2 - 1.5f * LSLAM_LOG_2PI - 0.5f * logf(detS);
}

/* the end of every 3-D evaluation: log N(y; 0, S), d2 = y^T S^-1 y; -1 when S is not positive
 * definite (d2, ll untouched) */
static inline int gauss3_eval(const float S[6], const float y[3], float *d2, float *ll)
{
    float Si[6];
    const float det = sym3_inv(S, Si);
    if (!(det > 0.0f)) {
        return -1;
    }
    *d2 = sym3_quad(Si, y);
    *ll = gauss3_ll(*d2, det);
    return 0;
}

#endif /* LSLAM_MAT_H */
