/* The landmark EKF of the FastSLAM variants (internal), for a landmark dimension D of 2 (planar:
 * range and bearing) or 3 (6-DoF: range, azimuth, elevation, or a body-frame point): one update
 * for both, static inline with D a constant at its call sites. Packed symmetric layouts as in
 * densekf.h: D = 2 {00, 01, 11}, D = 3 {00, 01, 02, 11, 12, 22}; H row-major D x D. */
#ifndef LSLAM_EKF_H
#define LSLAM_EKF_H

#include "densekf.h"
#include "mat.h"

/* S = H P H^T + Rn (packed) */
static inline void lslam_ekf_innov_cov(int D, const float *P, const float *H, const float *Rn, float *S)
{
    if (D == 2) {
        sym2_sandwich(H, P, S);
        S[0] += Rn[0];
        S[1] += Rn[1];
        S[2] += Rn[2];
    } else {
        sym3_sandwich(H, P, S);
        for (int q = 0; q < 6; q++) {
            S[q] += Rn[q];
        }
    }
}

/* The EKF update of the landmark (m, P) with innovation y, Jacobian H, measurement noise Rn and
 * S = H P H^T + Rn: K = P H^T S^-1, m += K y, P = (I - K H) P (I - K H)^T + K Rn K^T (Joseph:
 * symmetric and positive semi-definite whatever the rounding). Returns the innovation's
 * log-likelihood, NAN when S is not positive definite (nothing changed). O(D^3) */
static inline float lslam_ekf_update(int D, float *m, float *P, const float *y, const float *H, const float *Rn,
                                     const float *S)
{
    float Si[6];
    const float det = D == 2 ? sym2_inv(S, Si) : sym3_inv(S, Si);
    if (!(det > 0.0f)) {
        return NAN;
    }
    float Pf[3][3];
    float Sf[3][3];
    float Rf[3][3];
    for (int c = 0; c < D; c++) {
        for (int d = 0; d < D; d++) {
            const int q = c <= d ? lslam_sym_index(D, c, d) : lslam_sym_index(D, d, c);
            Pf[c][d] = P[q];
            Sf[c][d] = Si[q];
            Rf[c][d] = Rn[q];
        }
    }
    float PHt[3][3]; /* P H^T */
    for (int i = 0; i < D; i++) {
        for (int j = 0; j < D; j++) {
            float v = 0.0f;
            for (int k = 0; k < D; k++) {
                v += Pf[i][k] * H[D * j + k];
            }
            PHt[i][j] = v;
        }
    }
    float K[3][3];
    for (int i = 0; i < D; i++) {
        for (int j = 0; j < D; j++) {
            float v = 0.0f;
            for (int k = 0; k < D; k++) {
                v += PHt[i][k] * Sf[k][j];
            }
            K[i][j] = v;
        }
    }
    for (int i = 0; i < D; i++) {
        for (int k = 0; k < D; k++) {
            m[i] += K[i][k] * y[k];
        }
    }
    float A[3][3]; /* I - K H */
    for (int i = 0; i < D; i++) {
        for (int j = 0; j < D; j++) {
            float v = i == j ? 1.0f : 0.0f;
            for (int k = 0; k < D; k++) {
                v -= K[i][k] * H[D * k + j];
            }
            A[i][j] = v;
        }
    }
    float AP[3][3];
    float KR[3][3];
    for (int i = 0; i < D; i++) {
        for (int j = 0; j < D; j++) {
            float a = 0.0f;
            float b = 0.0f;
            for (int k = 0; k < D; k++) {
                a += A[i][k] * Pf[k][j];
                b += K[i][k] * Rf[k][j];
            }
            AP[i][j] = a;
            KR[i][j] = b;
        }
    }
    for (int i = 0; i < D; i++) {
        for (int j = i; j < D; j++) {
            float v = 0.0f;
            for (int k = 0; k < D; k++) {
                v += AP[i][k] * A[j][k] + KR[i][k] * K[j][k];
            }
            P[lslam_sym_index(D, i, j)] = v;
        }
    }
    const float d2 = D == 2 ? sym2_quad(Si, y[0], y[1]) : sym3_quad(Si, y);
    return D == 2 ? gauss_ll(d2, det) : gauss3_ll(d2, det);
}

#endif /* LSLAM_EKF_H */
