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

/* ---- the bounded variants' active set: freezing and covariance-intersection re-entry ------- */

/* 1 when each of the n values is exactly 0 (NaN is not) */
static inline int lslam_all_zero(const float *v, int n)
{
    int zero = 1;
    for (int q = 0; q < n; q++) {
        zero = zero && fabsf(v[q]) <= 0.0f;
    }
    return zero;
}

/* dep = C Ppp^-1 C^T, the part of the marginal Paa of the block at a that the robot's position
 * explains (C = Cov(theta_a, p)): what a frozen landmark keeps as correlated with the active
 * state (split covariance intersection). Kept within 0 <= dep <= Paa on the diagonal (rounding),
 * else the whole marginal; when Ppp is not positive definite, 0 if C is 0 (a landmark mapped
 * from a known pose: nothing of it is the robot's) and else the whole marginal. O(D^3) */
static inline void lslam_dkf_dep(const float *P, uint16_t st, int D, uint16_t a, const float *Paa, float *dep)
{
    const int nq = D == 2 ? 3 : 6;
    float C[9];
    for (int c = 0; c < D; c++) {
        for (int d = 0; d < D; d++) {
            C[D * c + d] = LSLAM_DKF(P, st, d, a + c);
        }
    }
    const int zero = lslam_all_zero(C, D * D);
    int ok = 0;
    if (D == 2) {
        const float Pp[3] = {LSLAM_DKF(P, st, 0, 0), LSLAM_DKF(P, st, 0, 1), LSLAM_DKF(P, st, 1, 1)};
        float Pi[3];
        if (sym2_inv(Pp, Pi) > 0.0f) {
            sym2_sandwich(C, Pi, dep);
            ok = 1;
        }
    } else {
        const float Pp[6] = {LSLAM_DKF(P, st, 0, 0), LSLAM_DKF(P, st, 0, 1), LSLAM_DKF(P, st, 0, 2),
                             LSLAM_DKF(P, st, 1, 1), LSLAM_DKF(P, st, 1, 2), LSLAM_DKF(P, st, 2, 2)};
        float Pi[6];
        if (sym3_inv(Pp, Pi) > 0.0f) {
            sym3_sandwich(C, Pi, dep);
            ok = 1;
        }
    }
    if (!ok && zero) {
        for (int q = 0; q < nq; q++) {
            dep[q] = 0.0f;
        }
        return;
    }
    for (int c = 0; c < D && ok; c++) {
        const int q = lslam_sym_index(D, c, c);
        ok = dep[q] >= 0.0f && !(dep[q] > Paa[q]);
    }
    if (!ok) {
        for (int q = 0; q < nq; q++) {
            dep[q] = Paa[q];
        }
    }
}

/* 1 when a frozen landmark's robot-explained part dep (packed D x D) is exactly 0: mapped from a
 * known pose, it is independent of the active state, and re-enters exactly (blockdiag(P, P_l),
 * the w -> 1 limit of the split intersection) instead of by the intersection, whose 1 / w would
 * inflate the active state at every re-entry for nothing */
static inline int lslam_dkf_independent(int D, const float *dep)
{
    return lslam_all_zero(dep, D == 2 ? 3 : 6);
}

/* The covariance-intersection weight of a re-entry: the w in [lo, hi] (25 points) that minimises
 * the trace of the robot position's covariance after fusing the observation (noise Q) of the
 * re-entering landmark (marginal Pj, its robot-correlated part Pdep): with A = Ppp / w and the
 * landmark's side Pj + Pdep (1 / (1 - w) - 1), trace(A - A (A + B)^-1 A), B = that side + Q.
 * All packed D x D. O(D^3) */
static inline float lslam_dkf_ci_weight(int D, const float *Pp, const float *Pj, const float *Pdep, const float *Q,
                                        float lo, float hi)
{
    float best_w = 0.5f * (lo + hi);
    float best_tr = INFINITY;
    enum { STEPS = 24 };
    for (int i = 0; i <= STEPS; i++) {
        const float w = lo + (hi - lo) * (float)i / (float)STEPS;
        const float iv = w / (1.0f - w); /* Pj + Pdep (1 / (1 - w) - 1) */
        float tr;
        if (D == 2) {
            const float A[3] = {Pp[0] / w, Pp[1] / w, Pp[2] / w};
            const float T[3] = {A[0] + Pj[0] + Pdep[0] * iv + Q[0], A[1] + Pj[1] + Pdep[1] * iv + Q[1],
                                A[2] + Pj[2] + Pdep[2] * iv + Q[2]};
            float Ti[3];
            if (!(sym2_inv(T, Ti) > 0.0f)) {
                continue;
            }
            const float Am[4] = {A[0], A[1], A[1], A[2]};
            float AT[4];
            mat2_mul_sym2(Am, Ti, AT);
            tr = A[0] + A[2] - (AT[0] * A[0] + AT[1] * A[1]) - (AT[2] * A[1] + AT[3] * A[2]);
        } else {
            float A[6];
            float T[6];
            for (int q = 0; q < 6; q++) {
                A[q] = Pp[q] / w;
                T[q] = A[q] + Pj[q] + Pdep[q] * iv + Q[q];
            }
            float Ti[6];
            if (!(sym3_inv(T, Ti) > 0.0f)) {
                continue;
            }
            float Am[9];
            for (int c = 0; c < 3; c++) {
                for (int d = 0; d < 3; d++) {
                    Am[3 * c + d] = A[c <= d ? lslam_sym_index(3, c, d) : lslam_sym_index(3, d, c)];
                }
            }
            float ATA[6]; /* A T^-1 A */
            sym3_sandwich(Am, Ti, ATA);
            tr = A[0] + A[3] + A[5] - (ATA[0] + ATA[3] + ATA[5]);
        }
        if (tr < best_tr) {
            best_tr = tr;
            best_w = w;
        }
    }
    return best_w;
}

/* the re-entry's scaling of the active state's covariance: P / w over the n x n in use (its
 * upper triangle). O(n^2) */
static inline void lslam_dkf_scale(float *P, uint16_t st, uint16_t n, float w)
{
    const float iw = 1.0f / w;
    for (uint16_t i = 0; i < n; i++) {
        float *row = &LSLAM_DKF(P, st, i, i);
        const size_t len = (size_t)(n - i);
        for (size_t j = 0; j < len; j++) {
            row[j] *= iw;
        }
    }
}

#endif /* LSLAM_DENSEKF_H */
