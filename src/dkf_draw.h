/* Association at a robot position drawn from the dense filter (internal; densekf.h's layout),
 * for a landmark dimension D of 2 or 3. */
#ifndef LSLAM_DKF_DRAW_H
#define LSLAM_DKF_DRAW_H

#include "densekf.h"

/* ---- association at a drawn robot position (docs/algorithm.md 6) -------------------------
 * Under unknown association the candidates of each observation are ranked at a robot position
 * drawn from the particle's own filter, so that particles alike in everything but that draw try
 * different associations where the map is ambiguous (what FastSLAM's sampled poses do). The
 * draw is dp ~ N(0, P_pp); given it, a block theta_a is N(theta_a + C w, P_aa - C Pi C^T) with
 * C = Cov(theta_a, p), Pi = P_pp^-1, w = Pi dp. */

/* dp drawn from N(0, P_pp) (D normals through P_pp's Cholesky factor) with Pi = P_pp^-1 (D x D
 * row-major) and w = Pi dp; 0, or -1 when P_pp is not positive definite (nothing drawn: a known
 * position, nothing to rank by) or its inverse is not finite (a determinant that underflows;
 * the normals taken then). O(D^3) */
static inline int lslam_dkf_draw_robot(const float *P, uint16_t st, int D, lslam_rng_t *rng, float *dp, float *w,
                                       float *Pi)
{
    float Pp[6] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    for (int c = 0; c < D; c++) {
        for (int d = c; d < D; d++) {
            Pp[lslam_sym_index(D, c, d)] = LSLAM_DKF(P, st, c, d);
        }
    }
    float Pip[6];
    if (!((D == 2 ? sym2_inv(Pp, Pip) : sym3_inv(Pp, Pip)) > 0.0f)) {
        return -1;
    }
    float L[9] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    for (int i = 0; i < D; i++) {
        for (int j = 0; j <= i; j++) {
            float v = Pp[lslam_sym_index(D, j, i)];
            for (int q = 0; q < j; q++) {
                v -= L[D * i + q] * L[D * j + q];
            }
            if (i == j) {
                L[D * i + i] = sqrtf(fmaxf(v, 0.0f));
            } else {
                L[D * i + j] = L[D * j + j] > 0.0f ? v / L[D * j + j] : 0.0f;
            }
        }
    }
    float g[3];
    for (int c = 0; c < D; c++) {
        g[c] = lslam_rng_normal(rng);
    }
    for (int c = 0; c < D; c++) {
        dp[c] = 0.0f;
        for (int q = 0; q <= c; q++) {
            dp[c] += L[D * c + q] * g[q];
        }
        for (int d = 0; d < D; d++) {
            Pi[D * c + d] = Pip[c <= d ? lslam_sym_index(D, c, d) : lslam_sym_index(D, d, c)];
        }
    }
    int finite = 1;
    for (int c = 0; c < D; c++) {
        w[c] = 0.0f;
        for (int d = 0; d < D; d++) {
            w[c] += Pi[D * c + d] * dp[d];
            finite = finite && isfinite(Pi[D * c + d]);
        }
        finite = finite && isfinite(w[c]);
    }
    return finite ? 0 : -1;
}

/* a block u with covariance Puu (packed D x D) and Cov(u, p) = C (D x D row-major) given the
 * drawn robot position p + dp: shift (D) such that the innovation of z = u - p given the draw is
 * y + shift (y = z_measured - (u - p) at the means), shift = dp - C w, and cov (packed), u's
 * covariance given the robot, Puu - C Pi C^T; the caller adds the measurement's noise. O(D^3) */
static inline void lslam_dkf_given_robot_c(int D, const float *C, const float *Puu, const float *dp, const float *w,
                                           const float *Pi, float *shift, float *cov)
{
    float CPi[9] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    for (int c = 0; c < D; c++) {
        shift[c] = dp[c];
        for (int d = 0; d < D; d++) {
            float v = 0.0f;
            for (int q = 0; q < D; q++) {
                v += C[D * c + q] * Pi[D * q + d];
            }
            CPi[D * c + d] = v;
            shift[c] -= C[D * c + d] * w[d];
        }
    }
    for (int c = 0; c < D; c++) {
        for (int d = c; d < D; d++) {
            float v = Puu[lslam_sym_index(D, c, d)];
            for (int q = 0; q < D; q++) {
                v -= CPi[D * c + q] * C[D * d + q];
            }
            cov[lslam_sym_index(D, c, d)] = v;
        }
    }
}

/* the same for u = theta_a + X, the dense block at a plus a part X of the measurement that is
 * correlated with the robot only (a proposal's deviation term, Cov(X, p) = Cx, D x D row-major,
 * NULL for none; its own variance the caller adds to cov): C = P_ap + Cx, Puu = P_aa. O(D^3) */
static inline void lslam_dkf_given_robot(const float *P, uint16_t st, int D, uint16_t a, const float *Cx,
                                         const float *dp, const float *w, const float *Pi, float *shift, float *cov)
{
    float C[9] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    float Puu[6] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    for (int c = 0; c < D; c++) {
        for (int d = 0; d < D; d++) {
            C[D * c + d] = LSLAM_DKF(P, st, d, a + c) + (Cx != NULL ? Cx[D * c + d] : 0.0f);
        }
        for (int d = c; d < D; d++) {
            Puu[lslam_sym_index(D, c, d)] = LSLAM_DKF(P, st, a + c, a + d);
        }
    }
    lslam_dkf_given_robot_c(D, C, Puu, dp, w, Pi, shift, cov);
}

#endif /* LSLAM_DKF_DRAW_H */
