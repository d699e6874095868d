/* The association bookkeeping shared by every filter (internal; src/assoc.c, types in
 * include/lslam/assoc.h). Use per scan: begin; per observation obs_begin, offer each evaluated
 * landmark (or offer_known), obs_end; resolve; decide each observation. */
#ifndef LSLAM_ASSOC_CORE_H
#define LSLAM_ASSOC_CORE_H

#include <math.h>

#include "lslam/assoc.h"
#include "lslam_assert.h"
#include "lslam/types.h"

/* what became of an observation */
enum { LSLAM_DEC_NONE = 0, LSLAM_DEC_MATCH = 1, LSLAM_DEC_NEW = 2, LSLAM_DEC_IGNORE = 3, LSLAM_DEC_FAR = 4 };

/* insert candidate (d2, ll, k, l) into the current observation's run (sorted by d2, capped at
 * LSLAM_MAX_CANDIDATES: the worst is dropped) */
void lslam_assoc_push(lslam_assoc_t *a, float d2, float ll, uint16_t k, uint16_t l);

static inline void lslam_assoc_begin(lslam_assoc_t *a)
{
    a->n_pair = 0;
    a->n_near = 0;
}
/* a confirmed landmark l within the retirement distance of observation k (room permitting: a
 * pair left out can only spare a landmark a contradiction) */
static inline void lslam_assoc_near(lslam_assoc_t *a, uint16_t k, uint16_t l)
{
    if (a->n_near < (uint16_t)(LSLAM_MAX_OBS * LSLAM_MAX_CANDIDATES)) {
        a->near_obs[a->n_near] = k;
        a->near_lm[a->n_near] = l;
        a->n_near++;
    }
}
/* observation k starts: no match, min_d2 infinite; far: beyond the sensor's range (decided);
 * known: it carries a known landmark id (known association) */
static inline void lslam_assoc_obs_begin(lslam_assoc_t *a, uint16_t k, int far, int known)
{
    a->known[k] = (uint8_t)(known != 0);
    a->match[k] = LSLAM_NONE;
    a->lmid[k] = LSLAM_ID_UNKNOWN;
    a->min_d2[k] = INFINITY;
    a->min_lm[k] = LSLAM_NONE;
    a->decision[k] = (uint8_t)(far ? LSLAM_DEC_FAR : LSLAM_DEC_NONE);
    a->first_ = a->n_pair;
    a->cnt_ = 0;
}
/* landmark l evaluated for observation k: min_d2 follows it; a candidate when d2 < gate */
static inline void lslam_assoc_offer(lslam_assoc_t *a, uint16_t k, uint16_t l, float d2, float ll, float gate)
{
    if (d2 < a->min_d2[k]) {
        a->min_d2[k] = d2;
        a->min_lm[k] = l;
    }
    if (d2 < gate) {
        lslam_assoc_push(a, d2, ll, k, l);
    }
}
/* known association: landmark l is observation k's own (a candidate whatever its distance) */
static inline void lslam_assoc_offer_known(lslam_assoc_t *a, uint16_t k, uint16_t l, float d2, float ll)
{
    lslam_assoc_push(a, d2, ll, k, l);
    a->min_d2[k] = d2;
    a->min_lm[k] = l;
}
static inline void lslam_assoc_obs_end(lslam_assoc_t *a)
{
    a->n_pair = (uint16_t)(a->first_ + a->cnt_);
}
/* claim landmark l for a match: 0 when an observation of this scan has it already, else marks
 * it and gives its id */
typedef int (*lslam_claim_fn)(void *ctx, uint16_t l, uint32_t *id);
/* every filter's claim (lslam_claim_fn) on a landmark with id lm_id last seen at scan *last_seen:
 * taken (0) when that is this scan, else it is seen now and *id = lm_id (1) */
static inline int lslam_assoc_claim_seen(uint32_t *last_seen, uint32_t scan, uint32_t lm_id, uint32_t *id)
{
    if (*last_seen == scan) {
        return 0;
    }
    *last_seen = scan;
    *id = lm_id;
    return 1;
}
/* pairs by decreasing likelihood, each observation takes its likeliest landmark not yet
 * claimed; fills match, lmid, decision and mlist; returns the matches */
uint16_t lslam_assoc_resolve(lslam_assoc_t *a, lslam_claim_fn claim, void *ctx, uint32_t *conflicts);
/* The joint compatibility test a variant offers (JCBB, Neira & Tardos 2001; docs/algorithm.md
 * section 7a): innov gives the innovation y (dim) of observation k against landmark l, cov the
 * covariance of two pairs' innovations (dim x dim, row-major; a pair with itself: its S, noise
 * included), both in the variant's terms of the particle in ctx. mode: 1 = search where the scan
 * is ambiguous (an observation with two candidates, or a landmark the candidate of two), 2 = every
 * scan with two matchable observations. z: the normal quantile of the gate's probability (joint
 * thresholds for any dof, lslam_joint_z). The counters: searches run, observations the search
 * left without their candidates, searches the budget cut short. */
typedef struct {
    void (*innov)(void *ctx, uint16_t k, uint16_t l, float *y);
    void (*cov)(void *ctx, uint16_t k1, uint16_t l1, uint16_t k2, uint16_t l2, float *C);
    void *ctx;
    uint8_t dim;
    uint8_t mode;
    uint16_t budget; /* joint tests the search may spend (the variants: LSLAM_JOINT_BUDGET) */
    float z;
    uint32_t *runs;
    uint32_t *unpaired;
    uint32_t *cut;
} lslam_joint_t;

/* the normal quantile z of a chi2 gate with dof degrees of freedom (Wilson-Hilferty), and the
 * chi2 threshold of the same probability for dof degrees (the joint test's) */
float lslam_joint_z(float gate, unsigned dof);
float lslam_joint_chi2(float z, unsigned dof);
/* the joint compatibility search over the scan's candidate pairs (when jc->mode asks for it):
 * the largest set of pairings, one landmark per observation and one observation per landmark,
 * whose stacked innovations pass the joint chi2 test at every step of the search (the first such
 * set of the most pairings in the search's order: candidates by d2, then none); the pairs it did
 * not choose are dropped (lm = LSLAM_NONE), so the resolution takes its choice. At most
 * LSLAM_JOINT_MAX observations (the ambiguous ones first; pairs of the others that name a chosen
 * landmark dropped), at most jc->budget joint tests of O((dim J)^2 dim) each; a search the budget
 * ends before its first complete hypothesis leaves the pairs to the greedy resolution. Telling the
 * ambiguous observations is O(q^2) in the scan's q candidate pairs (q <= LSLAM_MAX_OBS x
 * LSLAM_MAX_CANDIDATES; a handful where the map is not ambiguous). */
void lslam_assoc_joint(lslam_assoc_t *a, const lslam_joint_t *jc);

/* The band's new landmarks (band_new_scans, band_new_sep_m; docs/algorithm.md 7), either
 * dimension's: an observation left in the ignore band - its nearest landmark beyond the gate and
 * within new_chi2 - starts a landmark instead when that nearest landmark was seen within the last
 * `scans` scans (this one included: a landmark another observation of the scan took) and lies at
 * least sep_m from the observation. apart(ctx, k, l, &last_seen) gives the squared distance in
 * metres of observation k to landmark l and l's last sighting, in the dimension's terms. */
typedef struct {
    float (*apart)(void *ctx, uint16_t k, uint16_t l, uint32_t *last_seen);
    void *ctx;
    float gate;       /* gate_chi2: an ignored observation with a landmark inside it lost it in
                         the resolution, not to the band */
    float sep_m;      /* the least distance */
    uint32_t scan;    /* this scan */
    uint8_t scans;    /* the freshness; 0: off */
    uint32_t *started; /* counter: the band's observations started as landmarks */
} lslam_band_t;
/* 1 when the rule turns observation k, ignored, into a new landmark (then it is decided new) */
int lslam_assoc_band_new(lslam_assoc_t *a, uint16_t k, const lslam_band_t *band);

/* the end of a particle's scan, every filter's: the joint search (jc, NULL: none); resolve (claim); each of the n observations
 * without a match decided new or ignored (lslam_assoc_decide; the ignored counted, but those the
 * band's rule starts, band NULL: none); with
 * max_updates set, only the likeliest max_updates matches (the first of mlist) are for the
 * updates - the rest stay matched and unused, counted in *capped. *matched (may be NULL) gets
 * every match. Returns the matches to update with. */
uint16_t lslam_assoc_finish(lslam_assoc_t *a, uint16_t n, const lslam_joint_t *jc, lslam_claim_fn claim, void *ctx,
                            const lslam_band_t *band, float new_chi2, uint16_t max_updates, uint32_t *conflicts,
                            uint32_t *ignored, uint32_t *capped, uint32_t *matched);
/* Retirement's tally of a scan (docs/algorithm.md 7), either dimension's: the pairs near (the
 * confirmed landmarks within retire_chi2 of an observation, lslam_assoc_near) read against the
 * scan's decisions. A landmark not seen in this scan with a pair whose observation went elsewhere
 * (matched to another landmark, or started one) is contradicted - unless a pair of it has an
 * ignored observation (the band: evidence that it is there, poorly placed) - and counted once in
 * its record's contradictions since its last sighting (rec(ctx, l, &last_seen): the counter,
 * saturating at 255); retire_misses of them doom it. The doomed are left in near_obs[0 ..
 * count), highest index first (each removal moves the last record into the hole, never one still
 * to delete); the pairs are consumed. O(pairs) plus O(d^2) for d doomed. */
typedef uint8_t *(*lslam_retire_rec_fn)(void *ctx, uint16_t l, uint32_t *last_seen);
uint16_t lslam_assoc_retire_tally(lslam_assoc_t *a, uint32_t scan, uint8_t retire_misses, lslam_retire_rec_fn rec,
                                  void *ctx);

/* The detection part of a scan's likelihood, either dimension's (p_detect, docs/algorithm.md 6,
 * "The misses in the weights"): n_seen confirmed landmarks matched in the scan weigh log p_detect
 * each; of those expected in the sensor's view and not seen, the n_missed seen at the previous
 * scan weigh log(1 - p_detect) each and the n_missed_again not seen then log(1 - p_redetect)
 * (p_redetect 0: p_detect, misses independent); 0 while p_detect is 0 (off). Both in [0, 1)
 * (the parameter checks). */
float lslam_detection_loglik(float p_detect, float p_redetect, uint16_t n_seen, uint16_t n_missed,
                             uint16_t n_missed_again);

/* an observation without a match: new (no landmark within new_chi2, or known and unseen) or
 * ignored; returns 1 when ignored */
static inline int lslam_assoc_decide(lslam_assoc_t *a, uint16_t k, int known, float new_chi2)
{
    if (a->decision[k] != LSLAM_DEC_NONE) {
        return 0;
    }
    if (known) {
        a->decision[k] = isinf(a->min_d2[k]) ? LSLAM_DEC_NEW : LSLAM_DEC_IGNORE;
    } else {
        a->decision[k] = a->min_d2[k] > new_chi2 ? LSLAM_DEC_NEW : LSLAM_DEC_IGNORE;
    }
    return a->decision[k] == LSLAM_DEC_IGNORE;
}

#endif /* LSLAM_ASSOC_CORE_H */
