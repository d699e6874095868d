/* The 6-DoF revisit registration (internal3.h lslam3_revisit; docs/algorithm.md 10f), every
 * variant's: the scan's matched young landmarks against the old ones vote for the offset between
 * them; a consensus re-points the matches to the old landmarks and moves the position and the
 * young map by it. The variant adds the shift's variance to its own pose state (dense3.c,
 * fastslam3.c). Cost per particle: O(m L) votes + O(V^2) their consensus, only in scans with a
 * young match. */
#include <math.h>
#include <string.h>

#include "internal3.h"

/* landmark l's mean: in the dense state, or its frozen record's */
static float *lm_mean(lslam3_particle_t *pt, uint16_t l)
{
    lslam3_landmark_t *lm = &pt->lm[l];
    return lm->slot != LSLAM_NONE ? &pt->x[lslam3_slot_index(lm->slot)] : lm->m;
}

/* 1 when votes a and b agree (their offsets within tol^2 = t2 of each other) */
static int rv_agree(const lslam3_filter_t *f, uint16_t a, uint16_t b, float t2)
{
    const float e[3] = {f->rv[b].d[0] - f->rv[a].d[0], f->rv[b].d[1] - f->rv[a].d[1], f->rv[b].d[2] - f->rv[a].d[2]};
    return e[0] * e[0] + e[1] * e[1] + e[2] * e[2] < t2;
}

/* the young observations agreeing with vote a: each observation counted once (its votes are
 * consecutive) */
static uint16_t rv_support(const lslam3_filter_t *f, uint16_t nv, uint16_t a, float t2)
{
    uint16_t s = 0;
    uint16_t last = LSLAM_NONE;
    for (uint16_t j = 0; j < nv; j++) {
        if (f->rv[j].k != last && rv_agree(f, a, j, t2)) {
            s++;
            last = f->rv[j].k;
        }
    }
    return s;
}

/* The scan's matched young landmarks (started within revisit_young_scans) against the old ones
 * (unseen for revisit_old_scans) within revisit_radius_m and the drift bound: each pair votes for
 * the offset old - young. The offset with the most observations agreeing (within revisit_tol_m)
 * is taken when at least revisit_min and half the young ones seen agree, and no other offset
 * (beyond twice the tolerance) comes within 2 of its support; then each agreeing observation is
 * matched to its old landmark instead (the nearest to the mean offset t, one not seen in this
 * scan), the position and the young landmarks are moved by t together, with the tolerance's
 * size as their common variance for the update, and the particle is weighed for the offset
 * (log N(t; 0, |t|^2 / 3 I)). Matches re-pointed, none added. O(m L) + O(V^2), V votes at most
 * LSLAM3_REVISIT_VOTES. */
int lslam3_revisit(lslam3_filter_t *f, lslam3_particle_t *pt, float *logw, uint16_t nm, uint32_t *young_out, float *r2_out)
{
    const lslam3_params_t *prm = &f->prm;
    const uint32_t scan = f->scan;
    if (prm->revisit_min == 0u || prm->known_association != 0u || prm->localise != 0u ||
        scan <= (uint32_t)prm->revisit_young_scans + prm->revisit_old_scans) {
        return 0;
    }
    const uint32_t young_id = f->rv_id[(scan - prm->revisit_young_scans) % LSLAM3_REVISIT_RING];
    /* the history's reach: the oldest scan it still holds */
    const uint32_t oldest = scan >= LSLAM3_REVISIT_RING - 1u ? scan - (LSLAM3_REVISIT_RING - 1u) : 0u;
    const float R2 = prm->revisit_radius_m * prm->revisit_radius_m;
    const float t2 = prm->revisit_tol_m * prm->revisit_tol_m;
    lslam_assoc_t *as = &f->as;
    uint16_t nv = 0;
    uint16_t ny = 0;
    for (uint16_t i = 0; i < nm; i++) {
        const uint16_t k = as->mlist[i];
        const uint16_t y = as->match[k];
        if (pt->lm[y].id < young_id || pt->lm[y].id == LSLAM_ID_UNKNOWN) {
            continue;
        }
        ny++;
        const float *qy = lm_mean(pt, y);
        for (uint16_t l = 0; l < pt->n_lm && nv < LSLAM3_REVISIT_VOTES; l++) {
            const lslam3_landmark_t *lm = &pt->lm[l];
            if (scan - lm->last_seen < prm->revisit_old_scans || !lslam3_lm_confirmed(f, lm)) {
                continue;
            }
            const float *q = lm_mean(pt, l);
            const float d[3] = {q[0] - qy[0], q[1] - qy[1], q[2] - qy[2]};
            const float d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            /* the distance travelled since its last sighting (at most the history's reach) */
            const uint32_t since = lm->last_seen > oldest ? lm->last_seen : oldest;
            const float allow = prm->revisit_drift * (f->odo_m - f->rv_odo[since % LSLAM3_REVISIT_RING]) + prm->revisit_tol_m;
            if (d2 < R2 && d2 < allow * allow) {
                f->rv[nv].k = k;
                f->rv[nv].l = l;
                memcpy(f->rv[nv].d, d, sizeof(d));
                nv++;
            }
        }
    }
    if (ny < prm->revisit_min || nv == 0u) {
        return 0;
    }
    uint16_t best = 0;
    uint16_t bs = 0;
    for (uint16_t a = 0; a < nv; a++) {
        const uint16_t s = rv_support(f, nv, a, t2);
        if (s > bs) {
            bs = s;
            best = a;
        }
    }
    if (bs < prm->revisit_min || 2u * bs < ny) {
        return 0;
    }
    uint16_t second = 0;
    for (uint16_t a = 0; a < nv; a++) {
        if (!rv_agree(f, best, a, 4.0f * t2)) {
            const uint16_t s = rv_support(f, nv, a, t2);
            second = s > second ? s : second;
        }
    }
    if (bs < second + 2u) {
        f->cnt.revisit_refused++;
        return 0;
    }
    float t[3] = {0.0f, 0.0f, 0.0f};
    float cnt = 0.0f;
    for (uint16_t j = 0; j < nv; j++) {
        if (rv_agree(f, best, j, t2)) {
            for (int c = 0; c < 3; c++) {
                t[c] += f->rv[j].d[c];
            }
            cnt += 1.0f;
        }
    }
    for (int c = 0; c < 3; c++) {
        t[c] /= cnt;
    }
    /* the agreeing observations to their old landmarks (each old one once: claimed by the first) */
    for (uint16_t i = 0; i < nm; i++) {
        const uint16_t k = as->mlist[i];
        uint16_t bj = LSLAM_NONE;
        float bd = t2;
        for (uint16_t j = 0; j < nv; j++) {
            if (f->rv[j].k != k || pt->lm[f->rv[j].l].last_seen == scan) {
                continue;
            }
            const float e[3] = {f->rv[j].d[0] - t[0], f->rv[j].d[1] - t[1], f->rv[j].d[2] - t[2]};
            const float dd = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
            if (dd < bd) {
                bd = dd;
                bj = j;
            }
        }
        if (bj == LSLAM_NONE) {
            continue;
        }
        const uint16_t l = f->rv[bj].l;
        lslam3_landmark_t *lm = &pt->lm[l];
        lm->last_seen = scan;
        lslam3_lm_sighted(f, lm);
        as->match[k] = l;
        as->lmid[k] = lm->id;
    }
    /* the position and the young map moved by the offset together (in the filter and frozen),
     * the tolerance's size left as their common variance for the update to settle the rest; the
     * particle weighed for the offset, log N(t; 0, s2 I) with s2 = |t|^2 / 3 (at least the
     * tolerance's): a shift of the mean, not a covariance of the offset's size, which with a
     * precise sensor's noise the float filter could not carry */
    const float s2 = fmaxf((t[0] * t[0] + t[1] * t[1] + t[2] * t[2]) / 3.0f, t2 / 3.0f);
    *logw += -1.5f - 1.5f * logf(2.0f * LSLAM_PI * s2);
    for (int c = 0; c < 3; c++) {
        pt->x[c] += t[c];
    }
    for (uint16_t l = 0; l < pt->n_lm; l++) {
        lslam3_landmark_t *lm = &pt->lm[l];
        if (lm->id < young_id || lm->id == LSLAM_ID_UNKNOWN) {
            continue;
        }
        float *m = lm_mean(pt, l);
        for (int c = 0; c < 3; c++) {
            m[c] += t[c];
            if (lm->slot == LSLAM_NONE) { /* a record's marginal: the shift's variance */
                lm->P[lslam_sym_index(3, c, c)] += t2 / 3.0f;
            }
        }
    }
    f->cnt.revisits++;
    if (young_out != NULL) {
        *young_out = young_id;
    }
    if (r2_out != NULL) {
        *r2_out = t2 / 3.0f;
    }
    return 1;
}
