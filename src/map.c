/* Landmark pool of one particle: records, a hashed uniform grid for spatial queries, and the
 * list of tentative landmarks checked against negative evidence. All O(1) per call except where
 * noted; no allocation. */
#include <string.h>

#include "internal.h"

void lslam_grid_reset(lslam_particle_t *pt)
{
    for (uint32_t i = 0; i < LSLAM_GRID_BUCKETS; i++) {
        pt->grid[i] = LSLAM_NONE;
    }
}

static void grid_link(lslam_particle_t *pt, uint16_t l)
{
    const uint32_t b = lslam_grid_bucket(pt->lm[l].cx, pt->lm[l].cy);
    pt->lm[l].next = pt->grid[b];
    pt->grid[b] = l;
}

void lslam_grid_insert(const lslam_filter_t *f, lslam_particle_t *pt, uint16_t l, float x, float y)
{
    pt->lm[l].cx = lslam_grid_cell(f, x);
    pt->lm[l].cy = lslam_grid_cell(f, y);
    grid_link(pt, l);
}

void lslam_grid_remove(lslam_particle_t *pt, uint16_t l)
{
    const uint32_t b = lslam_grid_bucket(pt->lm[l].cx, pt->lm[l].cy);
    uint16_t *link = &pt->grid[b];
    while (*link != LSLAM_NONE) {
        if (*link == l) {
            *link = pt->lm[l].next;
            pt->lm[l].next = LSLAM_NONE;
            return;
        }
        link = &pt->lm[*link].next;
    }
    LSLAM_ASSERT(0);
}

void lslam_grid_move(const lslam_filter_t *f, lslam_particle_t *pt, uint16_t l, float x, float y)
{
    const int16_t cx = lslam_grid_cell(f, x);
    const int16_t cy = lslam_grid_cell(f, y);
    if (cx != pt->lm[l].cx || cy != pt->lm[l].cy) {
        lslam_grid_remove(pt, l);
        pt->lm[l].cx = cx;
        pt->lm[l].cy = cy;
        grid_link(pt, l);
    }
}

void lslam_lm_pos(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t l, float out[2])
{
    const lslam_landmark_t *lm = &pt->lm[l];
    if (lm->slot != LSLAM_NONE) {
        const uint16_t i = (uint16_t)(2u + 2u * lm->slot);
        out[0] = pt->x[i];
        out[1] = pt->x[i + 1u];
    } else {
        out[0] = lm->m[0];
        out[1] = lm->m[1];
    }
    (void)f;
}

uint16_t lslam_lm_put(lslam_filter_t *f, lslam_particle_t *pt, const float m[2], const float P[3], uint32_t id,
                      int tentative)
{
    if (pt->n_lm >= LSLAM_MAX_LANDMARKS || (tentative && pt->n_tent >= LSLAM_MAX_TENTATIVE)) {
        f->cnt.pool_full++;
        return LSLAM_NONE;
    }
    const uint16_t l = pt->n_lm++;
    lslam_landmark_t *lm = &pt->lm[l];
    memset(lm, 0, sizeof(*lm));
    lm->m[0] = m[0];
    lm->m[1] = m[1];
    if (P != NULL) {
        memcpy(lm->P, P, sizeof(lm->P));
    }
    lm->id = id;
    lm->last_seen = f->scan;
    lm->slot = LSLAM_NONE;
    lm->next = LSLAM_NONE;
    lm->hits = 1u;
    lm->confirmed = (uint8_t)(tentative ? 0u : 1u);
    if (tentative) {
        pt->tent[pt->n_tent++] = l;
    }
    lslam_grid_insert(f, pt, l, m[0], m[1]);
    return l;
}

uint16_t lslam_lm_add(lslam_filter_t *f, lslam_particle_t *pt, float x, float y, uint32_t id)
{
    /* the log's identity under known association; else the filter's own (an observation's id is
     * not the filter's business there) */
    const uint32_t own = f->next_id;
    const float m[2] = {x, y};
    const uint16_t l = lslam_lm_put(f, pt, m, NULL, f->prm.known_association != 0u ? id : own,
                                    f->prm.promote_hits > 1u);
    if (l == LSLAM_NONE) {
        return l;
    }
    if (f->prm.known_association == 0u) {
        f->next_id++;
        if (f->next_id == LSLAM_ID_UNKNOWN) {
            f->next_id = 1u; /* after 2^32 - 2 landmarks: the ids of landmarks that old repeat */
        }
    }
    f->cnt.new_landmarks++;
    return l;
}

static void tent_drop(lslam_particle_t *pt, uint16_t l)
{
    for (uint16_t i = 0; i < pt->n_tent; i++) {
        if (pt->tent[i] == l) {
            pt->tent[i] = pt->tent[--pt->n_tent];
            return;
        }
    }
}

static void tent_rename(lslam_particle_t *pt, uint16_t from, uint16_t to)
{
    for (uint16_t i = 0; i < pt->n_tent; i++) {
        if (pt->tent[i] == from) {
            pt->tent[i] = to;
            return;
        }
    }
}


void lslam_lm_remove(lslam_filter_t *f, lslam_particle_t *pt, uint16_t l)
{
    LSLAM_ASSERT(l < pt->n_lm && pt->lm[l].slot == LSLAM_NONE);
    lslam_grid_remove(pt, l);
    if (pt->lm[l].confirmed == 0u) {
        tent_drop(pt, l);
    }
    const lslam_variant_t *var = f->variant;
    if (var->lm_renamed != NULL) {
        var->lm_renamed(pt, l, LSLAM_NONE);
    }
    const uint16_t last = (uint16_t)(pt->n_lm - 1u);
    if (l != last) {
        /* move the last record into the hole and fix every reference to it */
        lslam_grid_remove(pt, last);
        pt->lm[l] = pt->lm[last];
        if (var->lm_renamed != NULL) {
            var->lm_renamed(pt, last, l);
        }
        grid_link(pt, l);
        if (pt->lm[l].slot != LSLAM_NONE) {
            pt->slot_lm[pt->lm[l].slot] = l;
        }
        if (pt->lm[l].confirmed == 0u) {
            tent_rename(pt, last, l);
        }
    }
    pt->n_lm = last;
}

void lslam_lm_hit(lslam_particle_t *pt, uint16_t l)
{
    lslam_landmark_t *lm = &pt->lm[l];
    if (lm->hits < 255u) {
        lm->hits++;
    }
    lm->misses = 0u; /* a tentative one's misses, a confirmed one's contradictions: since this sighting */
}

/* landmark l's contradictions and last sighting (lslam_assoc_retire_tally) */
static uint8_t *retire_rec(void *ctx, uint16_t l, uint32_t *last_seen)
{
    lslam_landmark_t *lm = &((lslam_particle_t *)ctx)->lm[l];
    *last_seen = lm->last_seen;
    return &lm->misses;
}

/* Retirement (prm.retire_misses; the rule in lslam_assoc_retire_tally): a duplicate - the same
 * post mapped twice, the later copy taking every sighting - is contradicted at every sighting of
 * its copy; a real landmark next to another one only where the sensor misses it. Not while
 * localising (the map is the one given: no pair is recorded then). */
static void lm_retire(lslam_filter_t *f, lslam_particle_t *pt, lslam_release_fn release)
{
    lslam_assoc_t *as = &f->scratch.as;
    if (f->prm.retire_misses == 0u || as->n_near == 0u) {
        return;
    }
    const uint16_t n_doomed = lslam_assoc_retire_tally(as, f->scan, f->prm.retire_misses, retire_rec, pt);
    for (uint16_t i = 0; i < n_doomed; i++) {
        const uint16_t l = as->near_obs[i];
        if (pt->lm[l].slot != LSLAM_NONE) { /* a slot only where the variant has release */
            LSLAM_ASSERT(release != NULL);
            release(f, pt, l);
        }
        lslam_lm_remove(f, pt, l);
        f->cnt.retired++;
    }
}

/* landmark position q in the sensor's footprint from the particle's pose, evidence_margin_m
 * inside its edges (range and field of view) */
int lslam_lm_in_view(const lslam_filter_t *f, const float pose[3], const float q[2])
{
    const lslam_params_t *prm = &f->prm;
    const float margin = prm->evidence_margin_m;
    const float r_max = prm->max_range_m - margin;
    const float half_fov = 0.5f * prm->fov_rad;
    const float dx = q[0] - pose[0];
    const float dy = q[1] - pose[1];
    const float r = sqrtf(dx * dx + dy * dy);
    int in_view = r < r_max && r > margin;
    if (in_view && half_fov < LSLAM_PI) {
        const float b = wrap_pi(atan2f(dy, dx) - pose[2]);
        in_view = fabsf(b) < half_fov - margin / r;
    }
    return in_view;
}

float lslam_lm_detection(const lslam_filter_t *f, const lslam_particle_t *pt)
{
    if (!(f->prm.p_detect > 0.0f)) {
        return 0.0f; /* off: no walk over the map */
    }
    uint16_t seen = 0u;
    uint16_t missed = 0u;
    uint16_t again = 0u; /* missed, and not seen at the previous scan either */
    for (uint16_t l = 0; l < pt->n_lm; l++) {
        const lslam_landmark_t *lm = &pt->lm[l];
        if (lm->confirmed == 0u) {
            continue; /* on probation: no part in the weights */
        }
        if (lm->last_seen == f->scan) {
            seen++;
            continue;
        }
        float q[2];
        lslam_lm_pos(f, pt, l, q);
        if (lslam_lm_in_view(f, pt->pose, q)) {
            if (lm->last_seen + 1u == f->scan) {
                missed++;
            } else {
                again++;
            }
        }
    }
    return lslam_detection_loglik(f->prm.p_detect, f->prm.p_redetect, seen, missed, again);
}

void lslam_lm_evidence(lslam_filter_t *f, lslam_particle_t *pt, lslam_release_fn release)
{
    const lslam_params_t *prm = &f->prm;
    lm_retire(f, pt, release);
    uint16_t i = 0;
    while (i < pt->n_tent) {
        const uint16_t l = pt->tent[i];
        lslam_landmark_t *lm = &pt->lm[l];
        if (lm->age < 255u) {
            lm->age++;
        }
        if (lm->last_seen == f->scan) { /* its misses start over: lslam_lm_hit */
            if (lm->hits >= prm->promote_hits) {
                lm->confirmed = 1u;
                pt->tent[i] = pt->tent[--pt->n_tent];
                f->cnt.promoted++;
                continue;
            }
        }
        if (prm->promote_scans != 0u && lm->age >= prm->promote_scans) { /* not confirmed in time */
            if (lm->slot != LSLAM_NONE && release != NULL) {
                release(f, pt, l);
            }
            lslam_lm_remove(f, pt, l);
            f->cnt.deleted++;
            continue;
        }
        if (lm->last_seen == f->scan) {
            i++;
            continue;
        }
        if (prm->delete_misses == 0u) {
            i++;
            continue;
        }
        float q[2];
        lslam_lm_pos(f, pt, l, q);
        if (lslam_lm_in_view(f, pt->pose, q) && ++lm->misses >= prm->delete_misses) {
            if (lm->slot != LSLAM_NONE && release != NULL) {
                release(f, pt, l);
            }
            lslam_lm_remove(f, pt, l); /* removes tent[i] (swap): re-examine index i */
            f->cnt.deleted++;
            continue;
        }
        i++;
    }
    /* keep room for the next scan's new landmarks: when the tentative list is more than 3/4 full (or full, for lists under 8),
     * evict the tentative landmarks seen longest ago (never one seen in this scan). Without this,
     * tentative landmarks that are never seen again (clutter out of view, or delete_misses = 0)
     * would fill the list and stop all mapping. O(T^2) at most, T = LSLAM_MAX_TENTATIVE. */
    const uint16_t keep = (uint16_t)(LSLAM_MAX_TENTATIVE - (LSLAM_MAX_TENTATIVE >= 8u ? LSLAM_MAX_TENTATIVE / 4u : 1u));
    while (pt->n_tent > keep) {
        uint16_t oldest = LSLAM_NONE;
        uint32_t age = 0u;
        for (uint16_t k = 0; k < pt->n_tent; k++) {
            const uint32_t a = f->scan - pt->lm[pt->tent[k]].last_seen;
            if (a > age) {
                age = a;
                oldest = pt->tent[k];
            }
        }
        if (oldest == LSLAM_NONE) {
            break; /* every tentative landmark was seen in this scan */
        }
        if (pt->lm[oldest].slot != LSLAM_NONE) {
            if (release == NULL) {
                break;
            }
            release(f, pt, oldest);
        }
        lslam_lm_remove(f, pt, oldest);
        f->cnt.evicted++;
    }
}
