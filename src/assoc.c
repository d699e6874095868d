/* Data association shared by every variant: candidates from the spatial grid, a Mahalanobis
 * gate, maximum-likelihood choice (paper eqs. 21-22) resolved globally over the scan so that two
 * observations never claim one landmark, and the ignore band between the gate and the
 * new-landmark threshold, and what becomes of the observations no landmark explained. Cost per
 * particle: O(m (cells + c log c)) + O(q log q) for q pairs. */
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
    for (uint16_t k = 0; k < n; k++) {
        if (sc->decision[k] == DEC_IGNORE && f->prm.weigh_ignored != 0u) {
            *logw += log_p0(f, k);
        }
        if (sc->decision[k] != DEC_NEW) {
            continue;
        }
        const uint16_t l = lslam_lm_add(f, pt, sc->wpt[k][0], sc->wpt[k][1], obs[k].id);
        if (l == LSLAM_NONE) {
            continue;
        }
        sc->lmid[k] = pt->lm[l].id;
        start(f, pt, k, l);
        *logw += log_p0(f, k);
    }
}

/* insert (d2, ll, k, l) into the candidate list of observation k, sorted by d2, capped */
static void push_candidate(lslam_scratch_t *sc, uint16_t first, uint16_t *cnt, float d2, float ll,
                           uint16_t k, uint16_t l)
{
    uint16_t pos = *cnt;
    if (pos == LSLAM_MAX_CANDIDATES) {
        if (!(d2 < sc->pair[first + pos - 1u].d2)) {
            return;
        }
        pos--; /* drop the worst */
    } else {
        (*cnt)++;
    }
    while (pos > 0u && sc->pair[first + pos - 1u].d2 > d2) {
        sc->pair[first + pos] = sc->pair[first + pos - 1u];
        pos--;
    }
    lslam_pair_t *p = &sc->pair[first + pos];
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

uint16_t lslam_associate(lslam_filter_t *f, lslam_particle_t *pt, const lslam_obs_t *obs, uint16_t n,
                         const float (*w)[2], lslam_eval_fn eval)
{
    lslam_scratch_t *sc = &f->scratch;
    const lslam_params_t *prm = &f->prm;
    const float r = prm->search_radius_m;
    const float r2 = r * r;
    sc->n_pair = 0;
    for (uint16_t k = 0; k < n; k++) {
        sc->match[k] = LSLAM_NONE;
        sc->lmid[k] = LSLAM_ID_UNKNOWN;
        sc->min_d2[k] = INFINITY;
        if (obs[k].range_m > prm->max_range_m) {
            sc->decision[k] = DEC_FAR;
            continue;
        }
        sc->decision[k] = DEC_NONE;
        const uint16_t first = sc->n_pair;
        uint16_t cnt = 0;
        if (prm->known_association != 0u && obs[k].id != LSLAM_ID_UNKNOWN) {
            for (uint16_t l = 0; l < pt->n_lm; l++) {
                float d2;
                float ll;
                if (pt->lm[l].id == obs[k].id && eval(f, pt, k, l, &d2, &ll) == 0) {
                    push_candidate(sc, first, &cnt, d2, ll, k, l);
                    sc->min_d2[k] = d2;
                    break;
                }
            }
            sc->n_pair = (uint16_t)(first + cnt);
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
                    if (d2 < sc->min_d2[k]) {
                        sc->min_d2[k] = d2;
                    }
                    if (d2 < prm->gate_chi2) {
                        push_candidate(sc, first, &cnt, d2, ll, k, l);
                    }
                }
            }
        }
        sc->n_pair = (uint16_t)(first + cnt);
    }

    /* order all pairs by likelihood (insertion sort: q is small, and the order is total) */
    const uint16_t q = sc->n_pair;
    for (uint16_t i = 0; i < q; i++) {
        uint16_t j = i;
        while (j > 0u && pair_before(&sc->pair[i], &sc->pair[sc->order[j - 1u]])) {
            sc->order[j] = sc->order[j - 1u];
            j--;
        }
        sc->order[j] = i;
    }
    uint16_t n_match = 0;
    for (uint16_t i = 0; i < q; i++) {
        const lslam_pair_t *p = &sc->pair[sc->order[i]];
        if (sc->match[p->obs] != LSLAM_NONE) {
            continue;
        }
        if (pt->lm[p->lm].last_seen == f->scan) { /* claimed by a likelier observation */
            f->cnt.conflicts++;
            continue;
        }
        sc->match[p->obs] = p->lm;
        sc->lmid[p->obs] = pt->lm[p->lm].id;
        sc->decision[p->obs] = DEC_MATCH;
        lslam_lm_seen(f, pt, p->lm);
        sc->mlist[n_match++] = p->obs;
    }
    for (uint16_t k = 0; k < n; k++) {
        if (sc->decision[k] != DEC_NONE) {
            continue;
        }
        if (prm->known_association != 0u && obs[k].id != LSLAM_ID_UNKNOWN) {
            sc->decision[k] = isinf(sc->min_d2[k]) ? DEC_NEW : DEC_IGNORE;
        } else {
            sc->decision[k] = sc->min_d2[k] > prm->new_chi2 ? DEC_NEW : DEC_IGNORE;
        }
        if (sc->decision[k] == DEC_IGNORE) {
            f->cnt.ignored++;
        }
    }
    f->cnt.matched += n_match;
    return n_match;
}
