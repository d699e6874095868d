/* Planar data association of every planar variant: the scan's observations placed in the world,
 * candidates from the particle's spatial grid (or by known id) evaluated by the variant, the
 * shared bookkeeping of src/assoc.c, and what becomes of the observations no landmark explained.
 * Cost per particle: O(m (cells + c)) evaluations + the resolution's ordering. */
#include "internal.h"

void lslam_obs_place(lslam_filter_t *f, float phi, float px, float py, uint16_t n)
{
    lslam_scratch_t *sc = &f->scratch;
    const lslam_params_t *prm = &f->prm;
    for (uint16_t k = 0; k < n; k++) {
        lslam_rb_to_rel(sc->rb[k][0], sc->rb[k][1], phi, prm->sigma_range_m, prm->sigma_bearing_rad, sc->z[k],
                        sc->Q[k]);
        sc->wpt[k][0] = px + sc->z[k][0];
        sc->wpt[k][1] = py + sc->z[k][1];
    }
}

void lslam_obs_world(lslam_filter_t *f, float px, float py, uint16_t n)
{
    lslam_scratch_t *sc = &f->scratch;
    for (uint16_t k = 0; k < n; k++) {
        sc->wpt[k][0] = px + sc->z[k][0];
        sc->wpt[k][1] = py + sc->z[k][1];
    }
}

float lslam_log_p0(const lslam_filter_t *f, float det_meas)
{
    return gauss_ll(f->prm.new_chi2, det_meas);
}

void lslam_unexplained(lslam_filter_t *f, lslam_particle_t *pt, float *logw, const lslam_obs_t *obs, uint16_t n,
                       lslam_p0_fn log_p0, lslam_start_fn start)
{
    lslam_scratch_t *sc = &f->scratch;
    *logw += lslam_lm_detection(f, pt); /* the misses (p_detect): before this scan's new landmarks */
    for (uint16_t k = 0; k < n; k++) {
        if (sc->as.decision[k] == DEC_IGNORE && f->prm.weigh_ignored != 0u) {
            *logw += log_p0(f, k);
        }
        if (sc->as.decision[k] != DEC_NEW) {
            continue;
        }
        if (f->prm.localise != 0u) { /* no new landmark: weighs as one would */
            f->cnt.unmapped++;
            *logw += log_p0(f, k);
            continue;
        }
        const uint16_t l = lslam_lm_add(f, pt, sc->wpt[k][0], sc->wpt[k][1], obs[k].id);
        if (l == LSLAM_NONE) {
            continue;
        }
        sc->as.lmid[k] = pt->lm[l].id;
        start(f, pt, k, l);
        *logw += log_p0(f, k);
    }
}

typedef struct {
    lslam_filter_t *f;
    lslam_particle_t *pt;
    const float (*w)[2]; /* the observations in the world, as the search placed them */
} claim_ctx_t;

/* a landmark seen in this scan is taken; else it is now */
static int claim(void *ctx, uint16_t l, uint32_t *id)
{
    claim_ctx_t *c = ctx;
    lslam_landmark_t *lm = &c->pt->lm[l];
    const int claimed = lslam_assoc_claim_seen(&lm->last_seen, c->f->scan, lm->id, id);
    if (claimed) {
        lslam_lm_hit(c->pt, l);
    }
    return claimed;
}

/* the band's rule (assoc_core.h): observation k's squared distance to landmark l, and l's last
 * sighting */
static float band_apart(void *ctx, uint16_t k, uint16_t l, uint32_t *last_seen)
{
    const claim_ctx_t *c = ctx;
    float q[2];
    lslam_lm_pos(c->f, c->pt, l, q);
    const float dx = q[0] - c->w[k][0];
    const float dy = q[1] - c->w[k][1];
    *last_seen = c->pt->lm[l].last_seen;
    return dx * dx + dy * dy;
}

uint16_t lslam_associate(lslam_filter_t *f, lslam_particle_t *pt, const lslam_obs_t *obs, uint16_t n,
                         const float (*w)[2], lslam_eval_fn eval, const lslam_joint_t *jc)
{
    lslam_scratch_t *sc = &f->scratch;
    const lslam_params_t *prm = &f->prm;
    const float r = prm->search_radius_m;
    const float r2 = r * r;
    lslam_assoc_t *as = &sc->as;
    lslam_assoc_begin(as);
    for (uint16_t k = 0; k < n; k++) {
        const int far = obs[k].range_m > prm->max_range_m;
        const int known = prm->known_association != 0u && obs[k].id != LSLAM_ID_UNKNOWN;
        lslam_assoc_obs_begin(as, k, far, known);
        if (far) {
            continue;
        }
        if (known) {
            /* the landmark with the observation's id: where the previous particle had it (the
             * particles are mostly copies of each other), else searched, O(L) */
            uint16_t l = sc->id_hint[k];
            if (l >= pt->n_lm || pt->lm[l].id != obs[k].id) {
                for (l = 0; l < pt->n_lm && pt->lm[l].id != obs[k].id; l++) {
                }
                sc->id_hint[k] = l;
            }
            float d2;
            float ll;
            if (l < pt->n_lm && eval(f, pt, k, l, &d2, &ll) == 0) {
                lslam_assoc_offer_known(as, k, l, d2, ll);
            }
            lslam_assoc_obs_end(as);
            continue;
        }
        const int16_t x0 = lslam_grid_cell(f, w[k][0] - r);
        const int16_t x1 = lslam_grid_cell(f, w[k][0] + r);
        const int16_t y0 = lslam_grid_cell(f, w[k][1] - r);
        const int16_t y1 = lslam_grid_cell(f, w[k][1] + r);
        for (int32_t cx = x0; cx <= x1; cx++) {
            for (int32_t cy = y0; cy <= y1; cy++) {
                const uint32_t b = lslam_grid_bucket((int16_t)cx, (int16_t)cy);
                for (uint16_t l = pt->grid[b]; l != LSLAM_NONE; l = pt->lm[l].next) {
                    const lslam_landmark_t *lm = &pt->lm[l];
                    if (lm->cx != cx || lm->cy != cy) {
                        continue;
                    }
                    float q[2];
                    lslam_lm_pos(f, pt, l, q);
                    const float dx = q[0] - w[k][0];
                    const float dy = q[1] - w[k][1];
                    if (dx * dx + dy * dy > r2) {
                        continue;
                    }
                    float d2;
                    float ll;
                    if (eval(f, pt, k, l, &d2, &ll) != 0) {
                        continue;
                    }
                    lslam_assoc_offer(as, k, l, d2, ll, prm->gate_chi2);
                    if (prm->retire_misses != 0u && prm->localise == 0u && d2 < prm->retire_chi2 && lm->confirmed != 0u) {
                        lslam_assoc_near(as, k, l);
                    }
                }
            }
        }
        lslam_assoc_obs_end(as);
    }
    claim_ctx_t cc = {f, pt, w};
    const lslam_band_t band = {band_apart, &cc, prm->gate_chi2, prm->band_new_sep_m, f->scan, prm->band_new_scans,
                               &f->cnt.band_started};
    return lslam_assoc_finish(as, n, jc, claim, &cc, prm->localise == 0u ? &band : NULL, prm->new_chi2, prm->max_updates,
                              &f->cnt.conflicts, &f->cnt.ignored, &f->cnt.capped, &f->cnt.matched);
}
