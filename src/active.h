/* The active set of the bounded L-SLAM variants (internal), for a landmark dimension D of 2
 * (planar) or 3 (6-DoF): one implementation for both, static inline with D a constant at its
 * call sites, as densekf.h. A particle's dense filter holds its active landmarks, one D-block a
 * slot (slot u at state index D + D u); the others are frozen in their records with their mean,
 * marginal covariance and the part of it the robot's position explained (Pdep). A landmark is
 * frozen when it has been unseen for a while or when a slot is needed (the least recently seen
 * one), and re-enters by covariance intersection when it is seen again (docs/algorithm.md 3).
 *
 * The bookkeeping reads the landmark records through their layout (lslam_lm_layout_t: where m,
 * P, Pdep, last_seen and slot sit in the planar or the 6-DoF record), so each filter keeps its
 * own record type. No allocation; costs are stated per function. */
#ifndef LSLAM_ACTIVE_H
#define LSLAM_ACTIVE_H

#include <stddef.h>
#include <stdint.h>

#include "densekf.h"
#include "lslam_assert.h"
#include "lslam/types.h"

/* ---- the matrix operations of freezing and re-entry ------------------------------------------ */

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

/* ---- the bookkeeping ------------------------------------------------------------------------- */

/* where the active set's fields sit in a landmark record (offsetof) */
typedef struct {
    size_t size;      /* bytes of one record */
    size_t m;         /* float[D]: the frozen mean */
    size_t P;         /* float[D (D + 1) / 2]: the frozen marginal, packed */
    size_t Pdep;      /* float[D (D + 1) / 2]: its robot-explained part */
    size_t last_seen; /* uint32_t: the scan of the last sighting */
    size_t slot;      /* uint16_t: the dense slot, LSLAM_NONE when frozen */
} lslam_lm_layout_t;

/* one particle's active set as the bookkeeping sees it */
typedef struct {
    float *x;           /* the dense mean [p, slot 0, slot 1, ...] */
    float *P;           /* its packed covariance, capacity st */
    uint16_t st;
    uint16_t *n_active; /* slots in use */
    uint16_t *slot_lm;  /* the landmark of each slot */
    unsigned char *lm;  /* the landmark records */
    const lslam_lm_layout_t *lay;
    uint32_t *frozen;    /* counters: landmarks frozen, re-entered */
    uint32_t *reentered;
} lslam_aset_t;

static inline unsigned char *lslam_aset_rec(const lslam_aset_t *s, uint16_t l)
{
    return s->lm + (size_t)l * s->lay->size;
}
static inline float *lslam_aset_m(const lslam_aset_t *s, uint16_t l)
{
    return (float *)(void *)(lslam_aset_rec(s, l) + s->lay->m);
}
static inline float *lslam_aset_Pl(const lslam_aset_t *s, uint16_t l)
{
    return (float *)(void *)(lslam_aset_rec(s, l) + s->lay->P);
}
static inline float *lslam_aset_Pdep(const lslam_aset_t *s, uint16_t l)
{
    return (float *)(void *)(lslam_aset_rec(s, l) + s->lay->Pdep);
}
static inline uint32_t lslam_aset_last_seen(const lslam_aset_t *s, uint16_t l)
{
    return *(const uint32_t *)(const void *)(lslam_aset_rec(s, l) + s->lay->last_seen);
}
static inline uint16_t *lslam_aset_slot(const lslam_aset_t *s, uint16_t l)
{
    return (uint16_t *)(void *)(lslam_aset_rec(s, l) + s->lay->slot);
}

/* the state index of slot u, and the state size in use */
static inline uint16_t lslam_aset_index(int D, uint16_t u)
{
    return (uint16_t)(D + D * u);
}
static inline uint16_t lslam_aset_dim(const lslam_aset_t *s, int D)
{
    return (uint16_t)(D + D * *s->n_active);
}

/* the packed D x D block at state index a */
static inline void lslam_aset_block(const float *P, uint16_t st, int D, uint16_t a, float *out)
{
    for (int c = 0; c < D; c++) {
        for (int d = c; d < D; d++) {
            out[lslam_sym_index(D, c, d)] = LSLAM_DKF(P, st, a + c, a + d);
        }
    }
}

/* swap slot u with the last slot, then drop the last one (marginalises it out). O(D n) */
static inline void lslam_aset_drop(const lslam_aset_t *s, int D, uint16_t u)
{
    LSLAM_ASSERT(u < *s->n_active && *lslam_aset_slot(s, s->slot_lm[u]) == u);
    const uint16_t last = (uint16_t)(*s->n_active - 1u);
    if (u != last) {
        lslam_dkf_swap(s->x, s->P, s->st, lslam_aset_dim(s, D), D, lslam_aset_index(D, u), lslam_aset_index(D, last));
        const uint16_t moved = s->slot_lm[last];
        s->slot_lm[u] = moved;
        *lslam_aset_slot(s, moved) = u;
    }
    *s->n_active = last;
}

/* landmark l out of its slot and out of the filter (marginalised out: a deletion) */
static inline void lslam_aset_release(const lslam_aset_t *s, int D, uint16_t l)
{
    uint16_t *slot = lslam_aset_slot(s, l);
    lslam_aset_drop(s, D, *slot);
    *slot = LSLAM_NONE;
}

/* freeze the landmark of slot u: its record keeps the mean, the marginal and the part of it the
 * robot explains; its cross-covariances are dropped. O(D n) */
static inline void lslam_aset_freeze(const lslam_aset_t *s, int D, uint16_t u)
{
    LSLAM_ASSERT(u < *s->n_active);
    const uint16_t a = lslam_aset_index(D, u);
    const uint16_t l = s->slot_lm[u];
    float *m = lslam_aset_m(s, l);
    float *Pl = lslam_aset_Pl(s, l);
    for (int c = 0; c < D; c++) {
        m[c] = s->x[a + c];
    }
    lslam_aset_block(s->P, s->st, D, a, Pl);
    lslam_dkf_dep(s->P, s->st, D, a, Pl, lslam_aset_Pdep(s, l));
    lslam_aset_drop(s, D, u);
    *lslam_aset_slot(s, l) = LSLAM_NONE;
    (*s->frozen)++;
}

/* a free slot of the cap: with evict set, the least recently seen landmark not seen in this scan
 * is frozen to make room when the set is full (counted in *evictions when not NULL); LSLAM_NONE
 * when there is none. O(K) + a freeze */
static inline uint16_t lslam_aset_get(const lslam_aset_t *s, int D, uint16_t cap, uint32_t scan, int evict,
                                      uint32_t *evictions)
{
    if (*s->n_active < cap) {
        return *s->n_active;
    }
    uint16_t best = LSLAM_NONE;
    uint32_t oldest = scan;
    for (uint16_t u = 0; u < *s->n_active && evict; u++) {
        const uint32_t ls = lslam_aset_last_seen(s, s->slot_lm[u]);
        if (ls < oldest) {
            oldest = ls;
            best = u;
        }
    }
    if (best == LSLAM_NONE) {
        return LSLAM_NONE;
    }
    lslam_aset_freeze(s, D, best);
    if (evictions != NULL) {
        (*evictions)++;
    }
    return *s->n_active;
}

/* landmark l into slot n_active with mean m and covariance C (packed): its cross-covariances
 * copied from the robot's rows when `correlated` (a new landmark theta = p + z), zero otherwise.
 * O(D n) */
static inline void lslam_aset_append(const lslam_aset_t *s, int D, uint16_t l, const float *m, const float *C,
                                     int correlated)
{
    LSLAM_ASSERT(lslam_aset_dim(s, D) + D <= s->st && *lslam_aset_slot(s, l) == LSLAM_NONE);
    lslam_dkf_append(s->x, s->P, s->st, lslam_aset_dim(s, D), D, m, C, correlated);
    const uint16_t u = (*s->n_active)++;
    s->slot_lm[u] = l;
    *lslam_aset_slot(s, l) = u;
}

/* frozen landmark l, observed with noise Q (packed), back into a slot (lslam_aset_get's) by
 * covariance intersection: blockdiag(P_active / w, P_l + dep (1 / (1 - w) - 1)) bounds the unknown
 * cross-covariance, dep = Pdep (split CI) or the whole P_l (plain), w the weight in [w_min, w_max]
 * that minimises the robot's covariance after the fusion. Returns -1 when no slot is free
 * (nothing changed), 0 when l re-entered exactly (independent of the active state: mapped from
 * a known pose), 1 when by intersection with *w set: the caller divides whatever else it keeps
 * on the active side (a proposal's deviation) by w. O(n^2) */
static inline int lslam_aset_reenter(const lslam_aset_t *s, int D, uint16_t l, const float *Q, uint16_t cap,
                                     uint32_t scan, int evict, uint32_t *evictions, int split, float w_min,
                                     float w_max, float *w)
{
    LSLAM_ASSERT(*lslam_aset_slot(s, l) == LSLAM_NONE);
    if (lslam_aset_get(s, D, cap, scan, evict, evictions) == LSLAM_NONE) {
        return -1;
    }
    const int nq = D == 2 ? 3 : 6;
    const float *Pl = lslam_aset_Pl(s, l);
    float dep[6];
    for (int q = 0; q < nq; q++) {
        dep[q] = split ? lslam_aset_Pdep(s, l)[q] : Pl[q];
    }
    float iv = 0.0f;
    int ci = 0;
    if (!lslam_dkf_independent(D, dep)) {
        float Pp[6];
        lslam_aset_block(s->P, s->st, D, 0u, Pp);
        *w = lslam_dkf_ci_weight(D, Pp, Pl, dep, Q, w_min, w_max);
        lslam_dkf_scale(s->P, s->st, lslam_aset_dim(s, D), *w);
        iv = *w / (1.0f - *w);
        ci = 1;
    }
    float C[6];
    for (int q = 0; q < nq; q++) {
        C[q] = Pl[q] + dep[q] * iv;
    }
    lslam_aset_append(s, D, l, lslam_aset_m(s, l), C, 0);
    (*s->reentered)++;
    return ci;
}

#endif /* LSLAM_ACTIVE_H */
