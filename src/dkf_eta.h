/* The proposal's deviation of the L-SLAM variants (internal; the dense filter's layout and
 * kernels of densekf.h), for a landmark dimension D of 2 or 3 and a deviation of E = 1 (the
 * planar heading) or 3 (the 6-DoF rotation) states. */
#ifndef LSLAM_DKF_ETA_H
#define LSLAM_DKF_ETA_H

#include "densekf.h"

/* ---- a proposal's deviation: drawn from its posterior given the scan ------------------------
 * The heading proposal (planar, E = 1) and the rotation proposal (6-DoF, E = 3) keep the
 * deviation eta of the interval since the last scan as a Gaussian jointly with the state:
 * eta ~ N(0, Se), Cov(p, eta) = Cpe (D x E row-major), independent of the landmarks. The scan's
 * matched observations z_k = theta_{a_k} - p - J_k eta + v_k (v_k ~ N(0, Q_k), J_k D x E
 * row-major) then give eta's posterior, from which it is drawn; the state is conditioned on the
 * draw. Two exact orders of that (docs/algorithm.md 3d): the stacked one below (eta's posterior
 * from the m observations' joint innovation, O((D m)^3); the draw; the prior conditioned on it,
 * which touches only p; the m updates without eta, O(D n^2) each) and the augmented one (eta
 * appended to the state, m updates of n + E states, then the state conditioned on the draw,
 * O(E n^2)). The stacked one is the cheaper while D m is small against n. */

/* 1 when the stacked order is the cheaper for m observations of a state of n, by estimated
 * instructions: the stacked innovation's build, Cholesky and solves (scalar, about 4 per
 * multiply-add, and some 200 per observation for its gathering, logarithm and the draw) against
 * the augmented order's extra work, its E conditionings of the whole state and its m updates E
 * states wider (vectorised, about 3 per 4 multiply-adds); 0 too when D m exceeds
 * LSLAM_PROPOSAL_STACK. Calibrated by callgrind on the benchmark drives with the square covariance
 * (docs/RESULTS.md); the packed triangle halves both orders' n^2 work, and halving the E n^2 term
 * here measured no better (kept) */
static inline int lslam_dkf_eta_first(int D, int E, uint16_t m, uint16_t n)
{
    const int32_t N = D * (int32_t)m;
    if (N > LSLAM_PROPOSAL_STACK) {
        return 0;
    }
    const int32_t stacked = 4 * (N * N * N / 6 + N * N * (5 + 3 * E + E * E) / 2) + 200 * (int32_t)m;
    const int32_t augmented = 3 * (E * (int32_t)n * (int32_t)n + 4 * D * E * (int32_t)m * (int32_t)n) / 4;
    return stacked <= augmented;
}

/* eta's posterior given the m observations (observation k: block a[k], z + D k, Q + NQ k packed,
 * J + D E k): its mean mu (E) and covariance Sig (E x E row-major); returns log p(z_1..m | past)
 * with eta marginalised, NAN when the stacked innovation covariance is not positive definite.
 * D m <= LSLAM_PROPOSAL_STACK; W: LSLAM_PROPOSAL_STACK^2 floats. O((D m)^3 + (D m)^2 E^2) */
static inline float lslam_dkf_eta_posterior(const float *x, const float *P, uint16_t st, int D, int E,
                                            const float *Se, const float *Cpe, uint16_t m, const uint16_t *a,
                                            const float *z, const float *Q, const float *J, float *restrict W,
                                            float *mu, float *Sig)
{
    const int N = D * (int)m;
    const int NQ = D == 2 ? 3 : 6;
    /* the lower triangle of the stacked S: row r = D k + c, column s = D l + d, s <= r */
    for (int r = 0; r < N; r++) {
        const int k = r / D;
        const int c = r % D;
        const float *Jk = J + (size_t)(D * E * k + E * c);
        const uint16_t i = (uint16_t)(a[k] + c);
        for (int s = 0; s <= r; s++) {
            const int l = s / D;
            const int d = s % D;
            const float *Jl = J + (size_t)(D * E * l + E * d);
            const uint16_t j = (uint16_t)(a[l] + d);
            float v = lslam_dkf_get(P, st, i, j) - lslam_dkf_get(P, st, (uint32_t)d, i) -
                      lslam_dkf_get(P, st, (uint32_t)c, j) + lslam_dkf_get(P, st, (uint32_t)c, (uint32_t)d);
            for (int q = 0; q < E; q++) {
                v += Cpe[E * c + q] * Jl[q] + Jk[q] * Cpe[E * d + q];
                for (int t = 0; t < E; t++) {
                    v += Jk[q] * Se[E * q + t] * Jl[t];
                }
            }
            if (k == l) {
                v += Q[NQ * k + (c <= d ? lslam_sym_index(D, c, d) : lslam_sym_index(D, d, c))];
            }
            W[r * N + s] = v;
        }
    }
    /* Cholesky S = L L^T in place; log det S from each observation's D pivots */
    float logdet = 0.0f;
    float blockdet = 1.0f;
    for (int j = 0; j < N; j++) {
        float v = W[j * N + j];
        for (int t = 0; t < j; t++) {
            v -= W[j * N + t] * W[j * N + t];
        }
        if (!(v > 0.0f)) {
            return NAN;
        }
        const float Ljj = sqrtf(v);
        W[j * N + j] = Ljj;
        blockdet *= v;
        if (j % D == D - 1) {
            logdet += logf(blockdet);
            blockdet = 1.0f;
        }
        const float inv = 1.0f / Ljj;
        for (int i = j + 1; i < N; i++) {
            float u = W[i * N + j];
            for (int t = 0; t < j; t++) {
                u -= W[i * N + t] * W[j * N + t];
            }
            W[i * N + j] = u * inv;
        }
    }
    /* w = L^-1 (z - zhat), V = L^-1 Cov(z, eta), Cov(z_k, eta) = -Cpe - J_k Se */
    float w[LSLAM_PROPOSAL_STACK];
    float V[LSLAM_PROPOSAL_STACK][3];
    for (int r = 0; r < N; r++) {
        const int k = r / D;
        const int c = r % D;
        const float *Jk = J + (size_t)(D * E * k + E * c);
        float u = z[D * k + c] - (x[a[k] + c] - x[c]);
        float cv[3];
        for (int q = 0; q < E; q++) {
            cv[q] = -Cpe[E * c + q];
            for (int t = 0; t < E; t++) {
                cv[q] -= Jk[t] * Se[E * t + q];
            }
        }
        for (int t = 0; t < r; t++) {
            const float L = W[r * N + t];
            u -= L * w[t];
            for (int q = 0; q < E; q++) {
                cv[q] -= L * V[t][q];
            }
        }
        const float inv = 1.0f / W[r * N + r];
        w[r] = u * inv;
        for (int q = 0; q < E; q++) {
            V[r][q] = cv[q] * inv;
        }
    }
    float d2 = 0.0f;
    for (int q = 0; q < E; q++) {
        mu[q] = 0.0f;
        for (int t = 0; t < E; t++) {
            Sig[E * q + t] = Se[E * q + t];
        }
    }
    for (int r = 0; r < N; r++) {
        d2 += w[r] * w[r];
        for (int q = 0; q < E; q++) {
            mu[q] += V[r][q] * w[r];
            for (int t = 0; t < E; t++) {
                Sig[E * q + t] -= V[r][q] * V[r][t];
            }
        }
    }
    return -0.5f * d2 - 0.5f * (float)N * LSLAM_LOG_2PI - 0.5f * logdet;
}

/* eta drawn from N(mu, Sig) (E x E row-major, overwritten) one component at a time, each from its
 * conditional given the ones drawn before it; a component whose conditional variance is at most
 * 1e-12 is its conditional mean (no normal drawn). O(E^3) */
static inline void lslam_dkf_eta_draw(int E, float *mu, float *Sig, lslam_rng_t *rng, float *eta)
{
    for (int c = 0; c < E; c++) {
        const float v = Sig[E * c + c];
        eta[c] = mu[c];
        if (!(v > 1e-12f)) {
            continue;
        }
        eta[c] += sqrtf(v) * lslam_rng_normal(rng);
        const float r = (eta[c] - mu[c]) / v;
        for (int j = c + 1; j < E; j++) {
            mu[j] += Sig[E * j + c] * r;
            for (int t = c + 1; t < E; t++) {
                Sig[E * j + t] -= Sig[E * j + c] * Sig[E * c + t] / v;
            }
        }
    }
}

/* the prior state conditioned on eta = the draw: only p moves (the landmarks are independent of
 * eta), each component in turn, one whose prior conditional variance is at most 1e-12 carrying
 * nothing. Se, Cpe as above. O(D^2 E + E^3) */
static inline void lslam_dkf_eta_condition_prior(float *x, float *P, uint16_t st, int D, int E, const float *Se,
                                                 const float *Cpe, const float *eta)
{
    float S[9];
    float C[9];
    float me[3] = {0.0f, 0.0f, 0.0f};
    for (int q = 0; q < E * E; q++) {
        S[q] = Se[q];
    }
    for (int q = 0; q < D * E; q++) {
        C[q] = Cpe[q];
    }
    for (int c = 0; c < E; c++) {
        const float v = S[E * c + c];
        if (!(v > 1e-12f)) {
            continue;
        }
        const float r = (eta[c] - me[c]) / v;
        for (int i = 0; i < D; i++) {
            x[i] += C[E * i + c] * r;
            for (int j = i; j < D; j++) {
                LSLAM_DKF(P, st, i, j) -= C[E * i + c] * C[E * j + c] / v;
            }
        }
        for (int j = c + 1; j < E; j++) {
            me[j] += S[E * j + c] * r;
            for (int i = 0; i < D; i++) {
                C[E * i + j] -= C[E * i + c] * S[E * c + j] / v;
            }
        }
        for (int j = c + 1; j < E; j++) {
            for (int t = c + 1; t < E; t++) {
                S[E * j + t] -= S[E * j + c] * S[E * c + t] / v;
            }
        }
    }
}

/* the augmented order's start: the deviation's E states appended at index n (the state grows to
 * n + E): mean 0, covariance Se, Cov(p, eta) = Cpe, none with the landmarks. O(E n) */
static inline void lslam_dkf_eta_append(float *x, float *P, uint16_t st, uint16_t n, int D, int E, const float *Se,
                                        const float *Cpe)
{
    for (int q = 0; q < E; q++) {
        const uint16_t e = (uint16_t)(n + q);
        size_t o = e; /* (i, e), from row i to i + 1 by st - i - 1 */
        for (uint16_t i = 0; i <= e; i++) {
            P[o] = 0.0f;
            o += (size_t)st - i - 1u;
        }
    }
    for (int q = 0; q < E; q++) {
        const uint16_t e = (uint16_t)(n + q);
        for (int c = 0; c < D; c++) {
            LSLAM_DKF(P, st, c, e) = Cpe[E * c + q];
        }
        for (int t = q; t < E; t++) {
            LSLAM_DKF(P, st, e, n + t) = Se[E * q + t];
        }
        x[e] = 0.0f;
    }
}

#endif /* LSLAM_DKF_ETA_H */
