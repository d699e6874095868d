/* The dense linear Kalman filter of the L-SLAM variants (internal), for a landmark dimension D of
 * 2 (planar) or 3 (6-DoF): one implementation for both, each function static inline with D a
 * constant at its call sites, so the compiler unrolls the loops over D and vectorises the loops
 * over the state. The state is x = [p (D), theta_1 (D), ..., theta_K (D), (extra)] with its
 * covariance P, the upper triangle packed row after row for a capacity of st states (row i holds
 * (i, i) .. (i, st - 1); st (st + 1) / 2 floats, LSLAM_DKF_PACKED); n is the state size in use.
 * The measurement of the landmark block at index a is the relative position z = theta - p
 * (- J e_last: an optional extra state at index e = n - 1 entering each component with
 * coefficient J[c], the planar heading proposal's deviation) with noise Q, packed symmetric:
 * D = 2 {00, 01, 11}, D = 3 {00, 01, 02, 11, 12, 22}. No allocation; the caller gives the
 * workspaces. */
#ifndef LSLAM_DENSEKF_H
#define LSLAM_DENSEKF_H

#include <stddef.h>
#include <stdint.h>

#include "lslam/config.h"
#include "lslam/rng.h"
#include "mat.h"

/* offset of entry (i, j), i <= j, in the packed upper triangle of capacity st */
static inline size_t lslam_dkf_off(uint16_t st, uint32_t i, uint32_t j)
{
    return (size_t)i * (2u * (size_t)st - i - 1u) / 2u + j; /* i st - i (i + 1) / 2: one product */
}
/* floats of rows 0 .. n - 1 of the packed triangle (what a copy of an n-state filter takes) */
static inline size_t lslam_dkf_rows_size(uint16_t st, uint16_t n)
{
    return lslam_dkf_off(st, n, n);
}
/* row i of the packed triangle: q[j] = P(i, j) for j >= i */
static inline const float *lslam_dkf_row_base(const float *P, uint16_t st, uint32_t i)
{
    return P + lslam_dkf_off(st, i, 0u);
}
/* entry (i, j) of P, i <= j (a row of the upper triangle is contiguous: &LSLAM_DKF(P, st, i, j)
 * + k is entry (i, j + k)) */
#define LSLAM_DKF(P, st, i, j) ((P)[lslam_dkf_off((st), (uint32_t)(i), (uint32_t)(j))])

/* entry (i, j) of the symmetric P for any i, j */
static inline float lslam_dkf_get(const float *P, uint16_t st, uint32_t i, uint32_t j)
{
    return i <= j ? LSLAM_DKF(P, st, i, j) : LSLAM_DKF(P, st, j, i);
}

/* out[i] = P(r, i), i < n: row r of the symmetric P, column r above the diagonal (walked by
 * the offset's step from row i to i + 1, st - i - 1), from it on row r. O(n) */
static inline void lslam_dkf_row_get(const float *P, uint16_t st, uint16_t n, uint16_t r, float *restrict out)
{
    const uint16_t k = r < n ? r : n;
    size_t o = r; /* (0, r) */
    for (uint16_t i = 0; i < k; i++) {
        out[i] = P[o];
        o += (size_t)st - i - 1u;
    }
    const float *row = P + o; /* (r, r) when k = r */
    for (size_t i = k; i < n; i++) {
        out[i] = row[i - k];
    }
}

/* index of entry (c, d), c <= d, in the packed D x D layout */
static inline int lslam_sym_index(int D, int c, int d)
{
    return D == 2 ? c + d : (c == 0 ? d : c + d + 1);
}

/* the largest rank of a pass: LSLAM_DKF_PASS_ROWS observation rows and 3 of a deviation's draw */
#define LSLAM_DKF_RANK_MAX 15
_Static_assert(LSLAM_DKF_PASS_ROWS + 3 <= LSLAM_DKF_RANK_MAX, "a pass's rank exceeds LSLAM_DKF_RANK_MAX");

/* P -= sum_r G_r M_r^T over the upper triangle of the first n states (R <= LSLAM_DKF_RANK_MAX): R rows of gain (G_r at
 * G + r ws) and of M (at M + r ws), one pass, R a constant at the call sites (the loop over r
 * unrolled, the one over a row vectorised). O(R n^2 / 2) */
LSLAM_KERNEL void lslam_dkf_rank_update(float *restrict P, uint16_t st, uint16_t n, int R, const float *restrict M,
                                         const float *restrict G, size_t ws)
{
    float *restrict row = P; /* row i from the diagonal on: (i, i), stepping by st - i */
    for (uint16_t i = 0; i < n; row += (size_t)st - i, i++) {
        const float *restrict Mi = M + i;
        /* the row's n - i entries rounded up to whole vectors of 4 where the row has room (no
         * scalar remainder): the entries past n are unused columns (written before they are next
         * read) and M is zero there (lslam_dkf_apply), so they only take - 0 */
        size_t len = ((size_t)(n - i) + 3u) & ~(size_t)3u;
        if (len > (size_t)st - i) {
            len = (size_t)st - i;
        }
        float g[LSLAM_DKF_RANK_MAX] = {0.0f};
        for (int r = 0; r < R; r++) {
            g[r] = G[(size_t)r * ws + i];
        }
        for (size_t j = 0; j < len; j++) {
            float v = g[0] * Mi[j];
            LSLAM_UNROLL
            for (int r = 1; r < R; r++) {
                v += g[r] * Mi[(size_t)r * ws + j];
            }
            row[j] -= v;
        }
    }
}

/* the pass of rank R (D b observations' rows and the deviation's conditionings, those of a
 * component without variance left out; at most LSLAM_DKF_PASS_ROWS + 3): one call with a
 * constant rank for each (only those the configuration can reach are compiled) */
static inline void lslam_dkf_apply(float *restrict P, uint16_t st, uint16_t n, int R, float *restrict M,
                                   const float *restrict G, size_t ws)
{
    for (int r = 0; r < R; r++) { /* M zero past n, where the rows run on to whole vectors */
        for (uint16_t j = n; j < n + 3u && j < st; j++) {
            M[(size_t)r * ws + j] = 0.0f;
        }
    }
#define LSLAM_DKF_RANK_CASE(r)                                                                                \
    case r:                                                                                                   \
        lslam_dkf_rank_update(P, st, n, r, M, G, ws);                                                         \
        break;
    switch (R) {
    case 0:
        break;
        LSLAM_DKF_RANK_CASE(1)
        LSLAM_DKF_RANK_CASE(2)
        LSLAM_DKF_RANK_CASE(3)
        LSLAM_DKF_RANK_CASE(4)
#if LSLAM_DKF_PASS_ROWS + 3 >= 5
        LSLAM_DKF_RANK_CASE(5)
#endif
#if LSLAM_DKF_PASS_ROWS + 3 >= 6
        LSLAM_DKF_RANK_CASE(6)
#endif
#if LSLAM_DKF_PASS_ROWS + 3 >= 7
        LSLAM_DKF_RANK_CASE(7)
#endif
#if LSLAM_DKF_PASS_ROWS + 3 >= 8
        LSLAM_DKF_RANK_CASE(8)
#endif
#if LSLAM_DKF_PASS_ROWS + 3 >= 9
        LSLAM_DKF_RANK_CASE(9)
#endif
#if LSLAM_DKF_PASS_ROWS + 3 >= 10
        LSLAM_DKF_RANK_CASE(10)
#endif
#if LSLAM_DKF_PASS_ROWS + 3 >= 11
        LSLAM_DKF_RANK_CASE(11)
#endif
#if LSLAM_DKF_PASS_ROWS + 3 >= 12
        LSLAM_DKF_RANK_CASE(12)
#endif
#if LSLAM_DKF_PASS_ROWS + 3 >= 13
        LSLAM_DKF_RANK_CASE(13)
#endif
#if LSLAM_DKF_PASS_ROWS + 3 >= 14
        LSLAM_DKF_RANK_CASE(14)
#endif
#if LSLAM_DKF_PASS_ROWS + 3 >= 15
        LSLAM_DKF_RANK_CASE(15)
#endif
    default: /* beyond LSLAM_DKF_PASS_ROWS + 3: never (the workspaces have no room for it) */
        if (R > 0 && R <= LSLAM_DKF_RANK_MAX) {
            lslam_dkf_rank_update(P, st, n, R, M, G, ws);
        }
        break;
    }
#undef LSLAM_DKF_RANK_CASE
}

/* A_c[i] -= sum_q Jc[3 c + q] X_q[i] for i < len, c < D, q < E (the rows X_q at X + q ws): the
 * deviation's part of an observation's M, one loop for the D rows */
LSLAM_KERNEL void lslam_dkf_less_jx(int D, int E, const float *Jc, const float *X, size_t ws,
                                    float *restrict A0, float *restrict A1, float *restrict A2, uint16_t len)
{
    const float *restrict X0 = X;
    const float *restrict X1 = X + ws;
    const float *restrict X2 = X + 2u * ws;
    for (uint16_t i = 0; i < len; i++) {
        float v[3] = {0.0f, 0.0f, 0.0f};
        for (int c = 0; c < D; c++) {
            const float *Jr = Jc + (size_t)(3 * c);
            v[c] = Jr[0] * X0[i];
            if (E > 1) {
                v[c] += Jr[1] * X1[i];
            }
            if (E > 2) {
                v[c] += Jr[2] * X2[i];
            }
        }
        A0[i] -= v[0];
        A1[i] -= v[1];
        if (D == 3) {
            A2[i] -= v[2];
        }
    }
}

/* observations of dimension D in one pass: LSLAM_DKF_PASS_ROWS / D (at least one: the rows are
 * at least 3; by default 4 planar, 2 in 6-DoF) */
static inline int lslam_dkf_batch_max(int D)
{
    return LSLAM_DKF_PASS_ROWS / D;
}

/* Kalman update with b <= lslam_dkf_batch_max(D) relative-position measurements (observation k: the
 * block at a[k], z + D k, noise Q + NQ k packed, NQ = D (D + 1) / 2), with E extra states (E = 0..D)
 * at the end of the state (indices e0 = n - E .. n - 1) entering observation k as
 * z = theta - p - J_k e (J + D E k row-major D x E: the proposals' deviation; NULL when E = 0),
 * in one pass over P (docs/algorithm.md 3e). Observation k's M_k = H_k P_k for the covariance
 * P_k the earlier ones leave, without forming P_k: M_k = H_k P - sum_{j<k} (H_k G_j) M_j
 * (D x D each); S_k = M_k H_k^T + Q_k, G_k = M_k^T S_k^-1 (G_k M_k is symmetric), x += G_k y_k
 * at once; then P -= sum_k G_k M_k on the upper triangle in one pass of rank D b. The same
 * posterior as b updates in turn, P read and written once. H_k P is read from rows a_k + c, c
 * and the extra states' of the symmetric P (above a row's diagonal, its column; the extra rows
 * gathered once; with appended, as lslam_dkf_eta_append left them: read from their few nonzero
 * entries, the landmarks' part of J X skipped). With rng (E > 0), the extra states are then drawn one at a time from their
 * conditionals (eta gets the draws) and the state conditioned on each in the same pass: the
 * column c_q of the covariance given the updates and the draws before q is formed from the
 * pending rows (O(D b n)), a component whose variance is at most 1e-12 is its mean (no normal
 * drawn); the extra states are not part of the state after it (their rows are left as they
 * come). Workspaces M (D b + E rows) and G (D b + E rows), row stride ws. Returns the sum of the
 * log-likelihoods of the b, each given the ones before it; NAN when an innovation covariance is
 * not positive definite (the observations before it applied, nothing of it or after it, no draw).
 * O((D b + E) n^2 / 2 + D^2 b^2 n / 2) */
static inline float lslam_dkf_update_batch(float *restrict x, float *restrict P, uint16_t st, uint16_t n, int D,
                                           int b, const uint16_t *a, const float *z, const float *Q,
                                           const float *J, int E, int appended, float *restrict M,
                                           float *restrict G, size_t ws, lslam_rng_t *rng, float *eta)
{
    const int NQ = D == 2 ? 3 : 6;
    const uint16_t e0 = (uint16_t)(n - (uint16_t)E);
    /* the extra states' rows, mostly a column of P, gathered once after the b observations' M;
     * just appended, they are zero but at p and among themselves (the landmarks' part of J X
     * then skipped) */
    float *restrict X = M + (size_t)(D * b) * ws;
    for (int q = 0; q < E; q++) {
        float *restrict Xq = X + (size_t)q * ws;
        if (appended) {
            for (uint16_t i = 0; i < e0; i++) {
                Xq[i] = 0.0f;
            }
            for (int c = 0; c < D; c++) {
                Xq[c] = LSLAM_DKF(P, st, c, e0 + q);
            }
            for (int t = 0; t < E; t++) {
                Xq[e0 + t] = lslam_dkf_get(P, st, (uint32_t)(e0 + q), (uint32_t)(e0 + t));
            }
        } else {
            lslam_dkf_row_get(P, st, n, (uint16_t)(e0 + q), Xq);
        }
    }
    const uint16_t jx_mid = appended ? (uint16_t)D : e0; /* J X over [0, jx_mid) and [e0, n) */
    const float *rob[3]; /* rob[c][i] = P(c, i) for i >= c: the robot's rows */
    for (int c = 0; c < D; c++) {
        rob[c] = lslam_dkf_row_base(P, st, (uint32_t)c);
    }
    float ll = 0.0f;
    for (int k = 0; k < b; k++) {
        const uint16_t ak = a[k];
        const uint16_t ab = (uint16_t)(ak + D);
        const float *Jk = E > 0 ? J + (size_t)(D * E * k) : NULL;
        float *restrict Mk = M + (size_t)(D * k) * ws;
        /* H_k P: row ak + c - row c (- J row e0 + q); above the block at ak, row ak + c is the
         * entries ak .. ak + D - 1 of each row i; from the block on, the rows themselves */
        size_t o = ak; /* (i, ak), from row i to i + 1 by st - i - 1 */
        for (uint16_t i = 0; i < ak; i++) {
            const float *ri = P + o;
            for (int c = 0; c < D; c++) {
                Mk[(size_t)c * ws + i] = ri[c] - (i >= c ? rob[c][i] : P[o - ak + (size_t)c]); /* (i, c) */
            }
            o += (size_t)st - i - 1u;
        }
        for (int c = 0; c < D; c++) {
            float *restrict Mc = Mk + (size_t)c * ws;
            for (int d = 0; d < D; d++) {
                Mc[ak + d] = lslam_dkf_get(P, st, (uint32_t)(ak + c), (uint32_t)(ak + d)) - LSLAM_DKF(P, st, c, ak + d);
            }
            if (ab < n) {
                const float *rac = &LSLAM_DKF(P, st, ak + c, ab); /* entries (ak + c, ab ..) */
                const float *rc = &LSLAM_DKF(P, st, c, ab);
                float *restrict Mab = Mc + ab;
                const size_t len = (size_t)(n - ab);
                for (size_t i = 0; i < len; i++) {
                    Mab[i] = rac[i] - rc[i];
                }
            }
        }
        /* the D rows of M_k together in each loop below (one load of X and M_j for all of them) */
        float *restrict A0 = Mk;
        float *restrict A1 = Mk + ws;
        float *restrict A2 = Mk + 2u * ws;
        if (E > 0) { /* less J_k X */
            float Jc[9];
            for (int c = 0; c < D; c++) {
                for (int q = 0; q < E; q++) {
                    Jc[3 * c + q] = Jk[E * c + q];
                }
            }
            lslam_dkf_less_jx(D, E, Jc, X, ws, A0, A1, A2, jx_mid);
            lslam_dkf_less_jx(D, E, Jc, X + e0, ws, A0 + e0, A1 + e0, A2 + e0, (uint16_t)(n - e0));
        }
        /* less the earlier observations' corrections: (H_k G_j)[c][d] from G_j's column d at
         * ak + c, c and the extra states */
        for (int j = 0; j < k; j++) {
            const float *Gj = G + (size_t)(D * j) * ws;
            float C[3][3];
            for (int c = 0; c < D; c++) {
                for (int d = 0; d < D; d++) {
                    const float *Gd = Gj + (size_t)d * ws;
                    float h = Gd[ak + c] - Gd[c];
                    for (int q = 0; q < E; q++) {
                        h -= Jk[E * c + q] * Gd[e0 + q];
                    }
                    C[c][d] = h;
                }
            }
            const float *restrict M0 = M + (size_t)(D * j) * ws;
            const float *restrict M1 = M0 + ws;
            const float *restrict M2 = M1 + ws;
            for (uint16_t i = 0; i < n; i++) {
                const float m0 = M0[i];
                const float m1 = M1[i];
                const float m2 = D == 3 ? M2[i] : 0.0f;
                A0[i] -= C[0][0] * m0 + C[0][1] * m1 + (D == 3 ? C[0][2] * m2 : 0.0f);
                A1[i] -= C[1][0] * m0 + C[1][1] * m1 + (D == 3 ? C[1][2] * m2 : 0.0f);
                if (D == 3) {
                    A2[i] -= C[2][0] * m0 + C[2][1] * m1 + C[2][2] * m2;
                }
            }
        }
        /* S = M H^T + Q, exactly symmetric; H^T's column c: +1 at ak + c, -1 at c, -J[c][q] at
         * e0 + q */
        float S[6] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
        for (int c = 0; c < D; c++) {
            const float *Mc = Mk + (size_t)c * ws;
            for (int d = c; d < D; d++) {
                const float *Md = Mk + (size_t)d * ws;
                float hd = Mc[ak + d] - Mc[d];
                float hc = Md[ak + c] - Md[c];
                for (int q = 0; q < E; q++) {
                    hd -= Jk[E * d + q] * Mc[e0 + q];
                    hc -= Jk[E * c + q] * Md[e0 + q];
                }
                S[lslam_sym_index(D, c, d)] = (c == d ? hd : 0.5f * (hd + hc)) + Q[NQ * k + lslam_sym_index(D, c, d)];
            }
        }
        float Si[6];
        const float det = D == 2 ? sym2_inv(S, Si) : sym3_inv(S, Si);
        if (!(det > 0.0f)) {
            lslam_dkf_apply(P, st, n, D * k, M, G, ws);
            return NAN;
        }
        float y[3] = {0.0f, 0.0f, 0.0f};
        for (int c = 0; c < D; c++) {
            float h = x[ak + c] - x[c];
            for (int q = 0; q < E; q++) {
                h -= Jk[E * c + q] * x[e0 + q];
            }
            y[c] = z[D * k + c] - h;
        }
        float Sf[3][3];
        for (int c = 0; c < D; c++) {
            for (int d = 0; d < D; d++) {
                Sf[c][d] = Si[c <= d ? lslam_sym_index(D, c, d) : lslam_sym_index(D, d, c)];
            }
        }
        float *restrict Gk = G + (size_t)(D * k) * ws;
        for (uint16_t i = 0; i < n; i++) {
            float dx = 0.0f;
            for (int c = 0; c < D; c++) {
                float g = Mk[i] * Sf[c][0];
                for (int d = 1; d < D; d++) {
                    g += Mk[(size_t)d * ws + i] * Sf[c][d];
                }
                Gk[(size_t)c * ws + i] = g;
                dx += g * y[c];
            }
            x[i] += dx;
        }
        const float d2 = D == 2 ? sym2_quad(Si, y[0], y[1]) : sym3_quad(Si, y);
        ll += D == 2 ? gauss_ll(d2, det) : gauss3_ll(d2, det);
    }
    int R = D * b;
    if (rng != NULL) {
        /* the extra states drawn: c_q = P(., e0 + q) given the updates (X_q less the pending
         * rows' part) and the draws before q, in place of X_q; each a row of the pass */
        for (int q = 0; q < E; q++) {
            const uint16_t e = (uint16_t)(e0 + q);
            float *restrict cq = X + (size_t)q * ws;
            for (int r = 0; r < D * b; r++) {
                const float mre = M[(size_t)r * ws + e];
                const float *restrict Gr = G + (size_t)r * ws;
                for (uint16_t i = 0; i < n; i++) {
                    cq[i] -= Gr[i] * mre;
                }
            }
            for (int t = D * b; t < R; t++) { /* the draws before q: rows c_t (M) and c_t / v_t (G) */
                const float cte = M[(size_t)t * ws + e];
                const float *restrict Gt = G + (size_t)t * ws;
                for (uint16_t i = 0; i < n; i++) {
                    cq[i] -= Gt[i] * cte;
                }
            }
            const float var = cq[e];
            eta[q] = x[e];
            if (!(var > 1e-12f)) {
                continue;
            }
            eta[q] += sqrtf(var) * lslam_rng_normal(rng);
            const float rr = (eta[q] - x[e]) / var;
            const float iv = 1.0f / var;
            float *restrict Gt = G + (size_t)R * ws;
            for (uint16_t i = 0; i < n; i++) {
                x[i] += cq[i] * rr;
                Gt[i] = cq[i] * iv;
            }
            float *Mt = M + (size_t)R * ws; /* c_q's row of the pass: where it is, unless a
                                             * component before it carried nothing */
            if (Mt != cq) {
                for (uint16_t i = 0; i < n; i++) {
                    Mt[i] = cq[i];
                }
            }
            R++;
        }
    }
    lslam_dkf_apply(P, st, n, R, M, G, ws);
    return ll;
}

/* one observation's update (lslam_dkf_update_batch with b = 1): the block at a, z, Q packed,
 * J (D x E) */
static inline float lslam_dkf_update(float *restrict x, float *restrict P, uint16_t st, uint16_t n, int D,
                                     uint16_t a, const float *z, const float *Q, const float *J, int E,
                                     float *restrict M, float *restrict G, size_t ws)
{
    return lslam_dkf_update_batch(x, P, st, n, D, 1, &a, z, Q, J, E, 0, M, G, ws, NULL, NULL);
}

/* m observations (laid out as for lslam_dkf_update_batch) applied in passes of at most
 * lslam_dkf_batch_max(D), split evenly (appended: the first pass's extra rows as just
 * appended), with rng the extra states drawn in the last (one pass for the
 * draw alone when m = 0); returns the sum of their log-likelihoods, NAN at the first innovation
 * covariance that is not positive definite (the ones before it applied, no draw) */
static inline float lslam_dkf_update_all(float *restrict x, float *restrict P, uint16_t st, uint16_t n, int D,
                                         uint16_t m, const uint16_t *a, const float *z, const float *Q,
                                         const float *J, int E, int appended, float *restrict M,
                                         float *restrict G, size_t ws, lslam_rng_t *rng, float *eta)
{
    const int NQ = D == 2 ? 3 : 6;
    const int bmax = lslam_dkf_batch_max(D);
    int passes = ((int)m + bmax - 1) / bmax;
    if (passes == 0 && rng != NULL) {
        passes = 1;
    }
    float ll = 0.0f;
    int k = 0;
    for (int p = 0; p < passes; p++) {
        const int b = ((int)m - k) / (passes - p); /* the rest, evenly */
        const int last = p == passes - 1;
        const float lp = lslam_dkf_update_batch(x, P, st, n, D, b, a + k, z + (size_t)(D * k), Q + (size_t)(NQ * k),
                                                E > 0 ? J + (size_t)(D * E * k) : NULL, E, appended && p == 0, M, G,
                                                ws, last ? rng : NULL, last ? eta : NULL);
        if (isnan(lp)) {
            return NAN;
        }
        ll += lp;
        k += b;
    }
    return ll;
}

/* The check after a scan's updates: every variance below lo (float rounding of P -= G M where a
 * state is known far better than the rest, e.g. a landmark seen with a tiny noise) raised to it,
 * each one counted in *repairs; -1 when a mean or a variance is not finite (the caller faults
 * the particle). O(n) */
static inline int lslam_dkf_check(float *x, float *P, uint16_t st, uint16_t n, float lo, uint32_t *repairs)
{
    int ok = 1;
    float *d = P; /* (i, i), stepping by st - i */
    for (uint16_t i = 0; i < n; d += (size_t)st - i, i++) {
        ok = ok && isfinite(x[i]) && isfinite(*d);
        if (*d < lo) {
            *d = lo;
            (*repairs)++;
        }
    }
    return ok ? 0 : -1;
}

/* swap the D-blocks at a < b (rows, columns and means): D transpositions of the indices
 * u = a + c, v = b + c, each exchanging (k, u) with (k, v) for every other k and (u, u) with
 * (v, v). O(D n) */
static inline void lslam_dkf_swap(float *x, float *P, uint16_t st, uint16_t n, int D, uint16_t a, uint16_t b)
{
    for (int c = 0; c < D; c++) {
        const uint32_t u = (uint32_t)a + (uint32_t)c;
        const uint32_t v = (uint32_t)b + (uint32_t)c;
        for (uint32_t k = 0; k < n; k++) {
            if (k == u || k == v) {
                continue;
            }
            float *pu = k <= u ? &LSLAM_DKF(P, st, k, u) : &LSLAM_DKF(P, st, u, k);
            float *pv = k <= v ? &LSLAM_DKF(P, st, k, v) : &LSLAM_DKF(P, st, v, k);
            const float t = *pu;
            *pu = *pv;
            *pv = t;
        }
        const float t = LSLAM_DKF(P, st, u, u);
        LSLAM_DKF(P, st, u, u) = LSLAM_DKF(P, st, v, v);
        LSLAM_DKF(P, st, v, v) = t;
        const float tx = x[u];
        x[u] = x[v];
        x[v] = tx;
    }
}

/* a new block at index n (the state grows to n + D) with mean m and covariance C (packed):
 * correlated - a new landmark theta = p + z, its rows copied from the robot's and C = Q added to
 * the robot block (C + P_pp); else uncorrelated with the rest (a covariance-intersection
 * re-entry). O(D n) */
static inline void lslam_dkf_append(float *x, float *P, uint16_t st, uint16_t n, int D, const float *m,
                                    const float *C, int correlated)
{
    const uint16_t a = n;
    for (uint16_t i = 0; i < n; i++) {
        for (int c = 0; c < D; c++) {
            LSLAM_DKF(P, st, i, a + c) = correlated ? lslam_dkf_get(P, st, i, (uint32_t)c) : 0.0f;
        }
    }
    for (int c = 0; c < D; c++) {
        for (int d = c; d < D; d++) {
            const float r = correlated ? LSLAM_DKF(P, st, c, d) : 0.0f;
            const float v = r + C[lslam_sym_index(D, c, d)];
            LSLAM_DKF(P, st, a + c, a + d) = v;
        }
        x[a + c] = m[c];
    }
}


#endif /* LSLAM_DENSEKF_H */
