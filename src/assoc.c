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
        if (a->match[p->obs] != LSLAM_NONE) {
            continue;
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


uint16_t lslam_assoc_finish(lslam_assoc_t *a, uint16_t n, lslam_claim_fn claim, void *ctx, float new_chi2,
                            uint16_t max_updates, uint32_t *conflicts, uint32_t *ignored, uint32_t *capped,
                            uint32_t *matched)
{
    const uint16_t nm = lslam_assoc_resolve(a, claim, ctx, conflicts);
    for (uint16_t k = 0; k < n; k++) {
        if (lslam_assoc_decide(a, k, a->known[k], new_chi2)) {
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
