/* The data-association bookkeeping shared by every filter (planar and 3-D): candidates per
 * observation sorted by Mahalanobis distance and capped, the maximum-likelihood choice (paper
 * eqs. 21-22) resolved globally over the scan so that two observations never claim one
 * landmark, and the decision for each observation no landmark explained (new, or the ignore
 * band between the gate and the new-landmark threshold). It knows nothing of geometry: the
 * caller evaluates the pairs. Cost: O(c) per offered pair, O(q^2) worst case for ordering q
 * pairs (insertion sort; q <= LSLAM_MAX_OBS * LSLAM_MAX_CANDIDATES). */
#include "assoc_core.h"

#include <math.h>
#include <stddef.h>

#include "lslam/types.h"



/* insert (d2, ll, k, l) into the candidate list of the current observation, sorted by d2, capped */
void lslam_assoc_push(lslam_assoc_t *a, float d2, float ll, uint16_t k, uint16_t l)
{
    const uint16_t first = a->first_;
    uint16_t pos = a->cnt_;
    LSLAM_ASSERT(k < LSLAM_MAX_OBS && first <= (uint32_t)k * LSLAM_MAX_CANDIDATES);
    if (pos == LSLAM_MAX_CANDIDATES) {
        if (!(d2 < a->pair[first + pos - 1u].d2)) {
            return;
        }
        pos--; /* drop the worst */
    } else {
        a->cnt_++;
    }
    while (pos > 0u && a->pair[first + pos - 1u].d2 > d2) {
        a->pair[first + pos] = a->pair[first + pos - 1u];
        pos--;
    }
    lslam_pair_t *p = &a->pair[first + pos];
    p->d2 = d2;
    p->ll = ll;
    p->obs = k;
    p->lm = l;
}




/* total order on pairs: larger likelihood first, then lower observation and landmark index */
static int pair_before(const lslam_pair_t *a, const lslam_pair_t *b)
{
    if (a->ll > b->ll) {
        return 1;
    }
    if (a->ll < b->ll) {
        return 0;
    }
    if (a->obs != b->obs) {
        return a->obs < b->obs;
    }
    return a->lm < b->lm;
}

float lslam_joint_z(float gate, unsigned dof)
{
    const float c = 2.0f / (9.0f * (float)dof);
    return (cbrtf(gate / (float)dof) - 1.0f + c) / sqrtf(c);
}

float lslam_joint_chi2(float z, unsigned dof)
{
    const float c = 2.0f / (9.0f * (float)dof);
    const float t = 1.0f - c + z * sqrtf(c);
    return (float)dof * t * t * t;
}

/* row r of the packed lower triangle */
static float *jrow(lslam_joint_scratch_t *w, uint32_t r)
{
    return &w->L[r * (r + 1u) / 2u];
}

/* pairing p added to the hypothesis' s pairings: its rows of the Cholesky factor, v and the
 * joint NIS; 1 when the hypothesis stays jointly compatible (then the rows are kept), else 0 */
static int joint_add(lslam_assoc_t *a, const lslam_joint_t *jc, uint16_t s, uint16_t p)
{
    lslam_joint_scratch_t *w = &a->jc;
    const uint32_t D = jc->dim;
    const uint32_t N = (uint32_t)s * D;
    const lslam_pair_t *pp = &a->pair[p];
    float y[3];
    float C[9];
    jc->innov(jc->ctx, pp->obs, pp->lm, y);
    /* B: the covariance of the previous pairings' innovations with this one's, then X = L^-1 B */
    for (uint16_t i = 0; i < s; i++) {
        const lslam_pair_t *q = &a->pair[w->path[i]];
        jc->cov(jc->ctx, q->obs, q->lm, pp->obs, pp->lm, C);
        for (uint32_t r = 0; r < D; r++) {
            for (uint32_t c = 0; c < D; c++) {
                w->X[(i * D + r) * 3u + c] = C[r * D + c];
            }
        }
    }
    for (uint32_t r = 0; r < N; r++) {
        const float *Lr = jrow(w, r);
        for (uint32_t c = 0; c < D; c++) {
            float acc = w->X[r * 3u + c];
            for (uint32_t t = 0; t < r; t++) {
                acc -= Lr[t] * w->X[t * 3u + c];
            }
            w->X[r * 3u + c] = acc / Lr[r];
        }
    }
    /* the Schur complement S - X^T X, its Cholesky factor, and v_p = Lpp^-1 (y - X^T v) */
    jc->cov(jc->ctx, pp->obs, pp->lm, pp->obs, pp->lm, C);
    float M[9];
    float u[3];
    for (uint32_t r = 0; r < D; r++) {
        u[r] = y[r];
        for (uint32_t t = 0; t < N; t++) {
            u[r] -= w->X[t * 3u + r] * w->v[t];
        }
        for (uint32_t c = 0; c < D; c++) {
            float acc = C[r * D + c];
            for (uint32_t t = 0; t < N; t++) {
                acc -= w->X[t * 3u + r] * w->X[t * 3u + c];
            }
            M[r * D + c] = acc;
        }
    }
    float Lp[9] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    float vp[3];
    float nis = w->nis[s];
    for (uint32_t r = 0; r < D; r++) {
        for (uint32_t c = 0; c <= r; c++) {
            float acc = M[r * D + c];
            for (uint32_t t = 0; t < c; t++) {
                acc -= Lp[r * 3u + t] * Lp[c * 3u + t];
            }
            if (r == c) {
                if (!(acc > 0.0f)) {
                    return 0; /* not positive definite (or NaN): not compatible */
                }
                Lp[r * 3u + r] = sqrtf(acc);
            } else {
                Lp[r * 3u + c] = acc / Lp[c * 3u + c];
            }
        }
        float acc = u[r];
        for (uint32_t t = 0; t < r; t++) {
            acc -= Lp[r * 3u + t] * vp[t];
        }
        vp[r] = acc / Lp[r * 3u + r];
        nis += vp[r] * vp[r];
    }
    if (!(nis < lslam_joint_chi2(jc->z, N + D))) {
        return 0;
    }
    for (uint32_t r = 0; r < D; r++) {
        float *Lr = jrow(w, N + r);
        for (uint32_t t = 0; t < N; t++) {
            Lr[t] = w->X[t * 3u + r];
        }
        for (uint32_t c = 0; c <= r; c++) {
            Lr[N + c] = Lp[r * 3u + c];
        }
        w->v[N + r] = vp[r];
    }
    w->nis[s + 1u] = nis;
    w->path[s] = p;
    return 1;
}

/* 1 when landmark l is a candidate of an observation other than k */
static int shared(const lslam_assoc_t *a, uint16_t k, uint16_t l)
{
    for (uint16_t i = 0; i < a->n_pair; i++) {
        if (a->pair[i].lm == l && a->pair[i].obs != k) {
            return 1;
        }
    }
    return 0;
}

void lslam_assoc_joint(lslam_assoc_t *a, const lslam_joint_t *jc)
{
    lslam_joint_scratch_t *w = &a->jc;
    if (jc == NULL || jc->mode == 0u || a->n_pair < 2u) {
        return;
    }
    /* the candidate runs (contiguous per observation, in observation order); the ambiguous ones
     * first, then the others, at most LSLAM_JOINT_MAX */
    uint16_t m = 0;
    int ambiguous = 0;
    for (int pass = 0; pass < 2; pass++) {
        for (uint16_t i = 0; i < a->n_pair;) {
            const uint16_t k = a->pair[i].obs;
            uint16_t e = i;
            int amb = 0;
            while (e < a->n_pair && a->pair[e].obs == k) {
                amb |= shared(a, k, a->pair[e].lm);
                e++;
            }
            amb |= (e - i) > 1;
            if (a->known[k] == 0u && (pass == 0) == (amb != 0) && m < LSLAM_JOINT_MAX) {
                w->obs[m] = k;
                w->run[m] = i;
                w->cnt[m] = (uint8_t)(e - i);
                m++;
            }
            ambiguous |= amb && a->known[k] == 0u;
            i = e;
        }
    }
    if (m < 2u || (jc->mode == 1u && !ambiguous)) {
        return;
    }
    (*jc->runs)++;
    /* depth first over the levels (observations), options: each candidate (by d2), then none;
     * a branch that cannot pair more observations than the best is cut */
    int best = -1;
    float best_nis = INFINITY;
    uint16_t budget = jc->budget;
    uint16_t s = 0;
    int j = 0;
    w->nis[0] = 0.0f;
    w->opt[0] = 0;
    for (;;) {
        if (j == (int)m) {
            if ((int)s > best || ((int)s == best && w->nis[s] < best_nis)) {
                best = (int)s;
                best_nis = w->nis[s];
                for (uint16_t q = 0; q < m; q++) {
                    w->best[q] = w->level_pair[q];
                }
            }
        } else {
            int advanced = 0;
            while (!advanced && w->opt[j] <= w->cnt[j]) {
                const uint8_t o = w->opt[j]++;
                const int rest = (int)m - j - 1;
                if (o == w->cnt[j]) { /* none */
                    if ((int)s + rest > best || best < 0) {
                        w->paired[j] = 0u;
                        w->level_pair[j] = LSLAM_NONE;
                        advanced = 1;
                    }
                    continue;
                }
                if ((int)s + 1 + rest <= best) {
                    w->opt[j] = w->cnt[j]; /* neither this nor a later candidate, nor none, can beat it */
                    w->opt[j]++;
                    break;
                }
                const uint16_t p = (uint16_t)(w->run[j] + o);
                int used = 0;
                for (uint16_t q = 0; q < s; q++) {
                    used |= a->pair[w->path[q]].lm == a->pair[p].lm;
                }
                if (used) {
                    continue;
                }
                if (budget == 0u) {
                    break;
                }
                budget--;
                if (joint_add(a, jc, s, p)) {
                    w->paired[j] = 1u;
                    w->level_pair[j] = p;
                    s++;
                    advanced = 1;
                }
            }
            if (budget == 0u && !advanced) {
                (*jc->cut)++;
                break;
            }
            if (advanced) {
                j++;
                if (j < (int)m) {
                    w->opt[j] = 0;
                }
                continue;
            }
        }
        /* back up one level: its pairing leaves the hypothesis */
        j--;
        if (j < 0) {
            break;
        }
        if (w->paired[j] != 0u) {
            s--;
            w->paired[j] = 0u;
        }
    }
    if (best < 0) {
        return; /* the budget spent before a hypothesis was complete: the greedy resolution */
    }
    /* keep the chosen pair of each observation in the test, no other pair naming its landmark */
    for (uint16_t q = 0; q < m; q++) {
        const uint16_t chosen = w->best[q];
        for (uint16_t i = w->run[q]; i < (uint16_t)(w->run[q] + w->cnt[q]); i++) {
            if (i != chosen) {
                a->pair[i].lm = LSLAM_NONE;
            }
        }
        if (chosen == LSLAM_NONE) {
            (*jc->unpaired)++;
            continue;
        }
        for (uint16_t i = 0; i < a->n_pair; i++) {
            if (i != chosen && a->pair[i].lm == a->pair[chosen].lm) {
                a->pair[i].lm = LSLAM_NONE;
            }
        }
    }
}

uint16_t lslam_assoc_resolve(lslam_assoc_t *a, lslam_claim_fn claim, void *ctx, uint32_t *conflicts)
{
    /* order all pairs by likelihood (insertion sort: q is small, and the order is total) */
    const uint16_t q = a->n_pair;
    for (uint16_t i = 0; i < q; i++) {
        uint16_t j = i;
        while (j > 0u && pair_before(&a->pair[i], &a->pair[a->order[j - 1u]])) {
            a->order[j] = a->order[j - 1u];
            j--;
        }
        a->order[j] = i;
    }
    uint16_t n_match = 0;
    for (uint16_t i = 0; i < q; i++) {
        const lslam_pair_t *p = &a->pair[a->order[i]];
        if (a->match[p->obs] != LSLAM_NONE || p->lm == LSLAM_NONE) {
            continue; /* matched, or a pair the joint search dropped */
        }
        uint32_t id;
        if (claim(ctx, p->lm, &id) == 0) { /* claimed by a likelier observation */
            (*conflicts)++;
            continue;
        }
        a->match[p->obs] = p->lm;
        a->lmid[p->obs] = id;
        a->decision[p->obs] = LSLAM_DEC_MATCH;
        a->mlist[n_match++] = p->obs;
    }
    return n_match;
}


int lslam_assoc_band_new(lslam_assoc_t *a, uint16_t k, const lslam_band_t *band)
{
    if (band == NULL || band->scans == 0u || a->known[k] != 0u || a->decision[k] != LSLAM_DEC_IGNORE ||
        !(a->min_d2[k] >= band->gate) || a->min_lm[k] == LSLAM_NONE) {
        return 0;
    }
    uint32_t last_seen = 0;
    const float d2 = band->apart(band->ctx, k, a->min_lm[k], &last_seen);
    if (band->scan - last_seen > (uint32_t)band->scans || !(d2 >= band->sep_m * band->sep_m)) {
        return 0;
    }
    a->decision[k] = LSLAM_DEC_NEW;
    (*band->started)++;
    return 1;
}

uint16_t lslam_assoc_finish(lslam_assoc_t *a, uint16_t n, const lslam_joint_t *jc, lslam_claim_fn claim, void *ctx,
                            const lslam_band_t *band, float new_chi2, uint16_t max_updates, uint32_t *conflicts,
                            uint32_t *ignored, uint32_t *capped, uint32_t *matched)
{
    lslam_assoc_joint(a, jc);
    const uint16_t nm = lslam_assoc_resolve(a, claim, ctx, conflicts);
    for (uint16_t k = 0; k < n; k++) {
        if (lslam_assoc_decide(a, k, a->known[k], new_chi2) && !lslam_assoc_band_new(a, k, band)) {
            (*ignored)++;
        }
    }
    if (matched != NULL) {
        *matched += nm;
    }
    if (max_updates != 0u && nm > max_updates) {
        /* the likeliest first (the resolution's order); the rest stay matched, unused */
        *capped += (uint32_t)(nm - max_updates);
        return max_updates;
    }
    return nm;
}

float lslam_detection_loglik(float p_detect, float p_redetect, uint16_t n_seen, uint16_t n_missed,
                             uint16_t n_missed_again)
{
    if (!(p_detect > 0.0f)) {
        return 0.0f;
    }
    const float p_again = p_redetect > 0.0f ? p_redetect : p_detect;
    return (float)n_seen * logf(p_detect) + (float)n_missed * logf(1.0f - p_detect) +
           (float)n_missed_again * logf(1.0f - p_again);
}

static int bit_get(const uint8_t *b, uint16_t l)
{
    return (b[l >> 3] >> (l & 7u)) & 1;
}
static void bit_put(uint8_t *b, uint16_t l, int v)
{
    const uint8_t m = (uint8_t)(1u << (l & 7u));
    b[l >> 3] = (uint8_t)(v ? (b[l >> 3] | m) : (b[l >> 3] & (uint8_t)~m));
}

uint16_t lslam_assoc_retire_tally(lslam_assoc_t *a, uint32_t scan, uint8_t retire_misses, lslam_retire_rec_fn rec,
                                  void *ctx)
{
    const uint16_t n = a->n_near;
    a->n_near = 0;
    for (uint16_t i = 0; i < n; i++) { /* the flags of this scan's landmarks cleared (whatever the
                                          * memory held: no state carried between scans) */
        LSLAM_ASSERT(a->near_lm[i] < LSLAM_RETIRE_BITS);
        bit_put(a->shielded, a->near_lm[i], 0);
        bit_put(a->counted, a->near_lm[i], 0);
    }
    for (uint16_t i = 0; i < n; i++) {
        if (a->decision[a->near_obs[i]] == LSLAM_DEC_IGNORE) {
            bit_put(a->shielded, a->near_lm[i], 1);
        }
    }
    uint16_t n_doomed = 0; /* written over near_obs[0 .. n_doomed), n_doomed <= i: read before */
    for (uint16_t i = 0; i < n; i++) {
        const uint16_t k = a->near_obs[i];
        const uint16_t l = a->near_lm[i];
        const uint8_t d = a->decision[k];
        const int other = d == LSLAM_DEC_NEW || (d == LSLAM_DEC_MATCH && a->match[k] != l);
        if (!other || bit_get(a->shielded, l) || bit_get(a->counted, l)) {
            continue;
        }
        bit_put(a->counted, l, 1);
        uint32_t last_seen;
        uint8_t *misses = rec(ctx, l, &last_seen);
        if (last_seen == scan) {
            continue;
        }
        if (*misses < 255u) {
            (*misses)++;
        }
        if (*misses >= retire_misses) {
            a->near_obs[n_doomed++] = l;
        }
    }
    for (uint16_t i = 1; i < n_doomed; i++) { /* highest index first */
        const uint16_t v = a->near_obs[i];
        uint16_t j = i;
        while (j > 0u && a->near_obs[j - 1u] < v) {
            a->near_obs[j] = a->near_obs[j - 1u];
            j--;
        }
        a->near_obs[j] = v;
    }
    return n_doomed;
}
