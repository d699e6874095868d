/* The 6-DoF association and landmark table (internal3.h), every variant's: the scan's points
 * placed in the world at the particle's rotation, candidates evaluated by the variant and
 * resolved by the shared bookkeeping (assoc.c), and what becomes of the observations no landmark
 * explained - their weight p0 and the new landmarks with their ids. Cost per particle: O(m L)
 * evaluations (those certainly beyond the thresholds cut after a few operations) + the
 * resolution's ordering. */
#include <string.h>

#include "internal3.h"

void lslam3_place(lslam3_filter_t *f, const lslam3_particle_t *pt, uint16_t n, int proposal)
{
    const lslam3_point_t *obs = f->pts;
    for (uint16_t k = 0; k < n; k++) {
        mat3_vec(pt->R, obs[k].z, f->z[k]);
        sym3_sandwich(pt->R, obs[k].Q, f->Q[k]);
        if (proposal) {
            /* J = [z]x R and the deviation's part of S: J Seta J^T - Cpe J^T - J Cpe^T */
            float K[9];
            lslam3_skew(f->z[k], K);
            float *J = f->Jeta[k];
            mat3_mul(K, pt->R, J);
            float JS[6];
            sym3_sandwich(J, pt->Seta, JS);
            for (int c = 0; c < 3; c++) {
                for (int d = c; d < 3; d++) {
                    float cj = 0.0f;
                    for (int q = 0; q < 3; q++) {
                        cj += pt->Cpe[3 * c + q] * J[3 * d + q] + J[3 * c + q] * pt->Cpe[3 * d + q];
                    }
                    f->Seta_z[k][lslam_sym_index(3, c, d)] = JS[lslam_sym_index(3, c, d)] - cj;
                }
            }
        }
    }
}

void lslam3_place_unexplained(lslam3_filter_t *f, const lslam3_particle_t *pt, uint16_t n)
{
    for (uint16_t k = 0; k < n; k++) {
        if (f->as.decision[k] == LSLAM_DEC_NEW || f->as.decision[k] == LSLAM_DEC_IGNORE) {
            mat3_vec(pt->R, f->pts[k].z, f->z[k]);
            sym3_sandwich(pt->R, f->pts[k].Q, f->Q[k]);
        }
    }
}

/* the landmark with id, or n_lm (absent; always for LSLAM_ID_UNKNOWN). O(L) */
uint16_t lslam3_find(const lslam3_particle_t *pt, uint32_t id)
{
    for (uint16_t l = 0; l < pt->n_lm && id != LSLAM_ID_UNKNOWN; l++) {
        if (pt->lm[l].id == id) {
            return l;
        }
    }
    return pt->n_lm;
}

typedef struct {
    lslam3_filter_t *f;
    lslam3_particle_t *pt;
} claim_ctx_t;

/* a landmark seen in this scan is taken; else it is now (assoc_core.h) */
static int claim(void *ctx, uint16_t l, uint32_t *id)
{
    claim_ctx_t *c = ctx;
    lslam3_landmark_t *lm = &c->pt->lm[l];
    const int claimed = lslam_assoc_claim_seen(&lm->last_seen, c->f->scan, lm->id, id);
    if (claimed) {
        lslam3_lm_sighted(c->f, lm);
    }
    return claimed;
}

/* the band's rule (assoc_core.h): point k's squared distance to landmark l at the particle's
 * position and rotation, and l's last sighting */
static float band_apart(void *ctx, uint16_t k, uint16_t l, uint32_t *last_seen)
{
    const claim_ctx_t *c = ctx;
    const lslam3_landmark_t *lm = &c->pt->lm[l];
    const float *m = lm->slot != LSLAM_NONE ? &c->pt->x[lslam3_slot_index(lm->slot)] : lm->m;
    float d2 = 0.0f;
    for (int i = 0; i < 3; i++) {
        const float d = m[i] - (c->pt->x[i] + c->f->z[k][i]);
        d2 += d * d;
    }
    *last_seen = lm->last_seen;
    return d2;
}

/* the scan's association for one particle (assoc.c): every landmark evaluated (those certainly
 * beyond both thresholds cut after a few operations), or the one with the observation's id;
 * resolved over the scan; the rest decided new or ignored. Returns the matches, listed in
 * as.mlist by likelihood; under sampled association the variant sets f->adraw before. O(m L) */
uint16_t lslam3_associate(lslam3_filter_t *f, lslam3_particle_t *pt, uint16_t n, lslam3_eval_fn eval,
                          const lslam_joint_t *jc)
{
    if (n > LSLAM3_MAX_OBS) { /* checked by the call; the bound again for the compiler */
        n = LSLAM3_MAX_OBS;
    }
    const lslam3_params_t *prm = &f->prm;
    const lslam3_point_t *obs = f->pts;
    lslam_assoc_t *as = &f->as;
    const int retire = prm->retire_misses != 0u && prm->localise == 0u;
    /* beyond both thresholds (new_chi2 >= gate_chi2) and retirement's: cut unevaluated */
    const float far = retire && prm->retire_chi2 > prm->new_chi2 ? prm->retire_chi2 : prm->new_chi2;
    lslam_assoc_begin(as);
    for (uint16_t k = 0; k < n; k++) {
        const int known = prm->known_association != 0u && obs[k].id != LSLAM_ID_UNKNOWN;
        lslam_assoc_obs_begin(as, k, 0, known);
        /* every landmark; under known association only the one with the id, looked up where the
         * previous particle had it (the particles are mostly copies), else searched */
        uint16_t l0 = 0;
        uint16_t l1 = pt->n_lm;
        if (known) {
            l0 = f->id_hint[k];
            if (l0 >= pt->n_lm || pt->lm[l0].id != obs[k].id) {
                l0 = lslam3_find(pt, obs[k].id);
                f->id_hint[k] = l0;
            }
            l1 = l0 < pt->n_lm ? (uint16_t)(l0 + 1u) : l0;
        }
        for (uint16_t l = l0; l < l1; l++) {
            float d2;
            float ll;
            if (eval(f, pt, k, l, known ? 0.0f : far, &d2, &ll) != 0) {
                continue;
            }
            if (known) {
                lslam_assoc_offer_known(as, k, l, d2, ll);
            } else {
                lslam_assoc_offer(as, k, l, d2, ll, prm->gate_chi2);
                if (retire && d2 < prm->retire_chi2 && lslam3_lm_confirmed(f, &pt->lm[l])) {
                    lslam_assoc_near(as, k, l);
                }
            }
        }
        lslam_assoc_obs_end(as);
    }
    claim_ctx_t cc = {f, pt};
    const lslam_band_t band = {band_apart, &cc, prm->gate_chi2, prm->band_new_sep_m, f->scan, prm->band_new_scans,
                               &f->cnt.band_started};
    return lslam_assoc_finish(as, n, jc, claim, &cc, prm->localise == 0u ? &band : NULL, prm->new_chi2, prm->max_updates,
                              &f->cnt.conflicts, &f->cnt.ignored, &f->cnt.capped, &f->cnt.matched);
}

/* the sensor's view's centre direction in the body frame (view_yaw_rad, view_pitch_rad), as
 * the cosines and sines that turn a body vector into the view's frame; worked out once a
 * particle's walk (yaw 0, pitch 0: the identity, bit for bit) */
typedef struct {
    float cy, sy, cp, sp;
} view_dir_t;

static view_dir_t view_dir(const lslam3_params_t *prm)
{
    return (view_dir_t){cosf(prm->view_yaw_rad), sinf(prm->view_yaw_rad), cosf(prm->view_pitch_rad),
                        sinf(prm->view_pitch_rad)};
}

/* 1 when world point q is inside the sensor's view from the particle's pose, view_margin_m
 * inside its edges (the planar filters' lm_in_view, in 3-D): its range, azimuth and elevation
 * about the view's centre direction (body X by default), as an observation's (model3.c) */
static int in_view(const lslam3_filter_t *f, const lslam3_particle_t *pt, const view_dir_t *vd, const float q[3])
{
    const lslam3_params_t *prm = &f->prm;
    const float d[3] = {q[0] - pt->x[0], q[1] - pt->x[1], q[2] - pt->x[2]};
    float b[3]; /* R^T d: the body frame */
    for (int i = 0; i < 3; i++) {
        b[i] = pt->R[i] * d[0] + pt->R[3 + i] * d[1] + pt->R[6 + i] * d[2];
    }
    /* into the view's frame: Rz(yaw)^T, then Ry(pitch) turning (cos p, 0, sin p) onto X */
    const float u = vd->cy * b[0] + vd->sy * b[1];
    const float v[3] = {vd->cp * u + vd->sp * b[2], vd->cy * b[1] - vd->sy * b[0], vd->cp * b[2] - vd->sp * u};
    const float r = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    const float margin = prm->view_margin_m;
    if (!(r > margin && r < prm->view_range_m - margin)) {
        return 0;
    }
    const float ang = margin / r; /* the margin as an angle at that range */
    const float az = atan2f(v[1], v[0]);
    const float el = atan2f(v[2], sqrtf(v[0] * v[0] + v[1] * v[1]));
    const int az_in = prm->view_az_rad >= 2.0f * LSLAM_PI || fabsf(az) < 0.5f * prm->view_az_rad - ang;
    const int el_in = prm->view_el_rad >= LSLAM_PI || fabsf(el) < 0.5f * prm->view_el_rad - ang;
    return az_in && el_in;
}

/* the misses in the weights (prm.p_detect > 0; the planar lslam_lm_detection): the confirmed
 * landmarks matched in this scan and those expected in the view and not, weighed by
 * lslam_detection_loglik. Before the scan's new landmarks. O(L) */
static float detection(const lslam3_filter_t *f, const lslam3_particle_t *pt)
{
    if (!(f->prm.p_detect > 0.0f)) {
        return 0.0f; /* off: no walk over the map */
    }
    uint16_t seen = 0u;
    uint16_t missed = 0u;
    uint16_t again = 0u; /* missed, and not seen at the previous scan either */
    const view_dir_t vd = view_dir(&f->prm);
    for (uint16_t l = 0; l < pt->n_lm; l++) {
        const lslam3_landmark_t *lm = &pt->lm[l];
        if (!lslam3_lm_confirmed(f, lm)) {
            continue; /* on probation: no part in the weights */
        }
        if (lm->last_seen == f->scan) {
            seen++;
        } else if (in_view(f, pt, &vd, lm->slot != LSLAM_NONE ? &pt->x[lslam3_slot_index(lm->slot)] : lm->m)) {
            if (lm->last_seen + 1u == f->scan) {
                missed++;
            } else {
                again++;
            }
        }
    }
    return lslam_detection_loglik(f->prm.p_detect, f->prm.p_redetect, seen, missed, again);
}

void lslam3_unexplained(lslam3_filter_t *f, lslam3_particle_t *pt, float *logw, uint16_t n, lslam3_noise_fn noise,
                        lslam3_start_fn start)
{
    const lslam3_params_t *prm = &f->prm;
    const lslam3_point_t *obs = f->pts;
    const lslam_assoc_t *as = &f->as;
    *logw += detection(f, pt); /* the misses (p_detect): before this scan's new landmarks */
    for (uint16_t k = 0; k < n; k++) {
        const uint8_t d = as->decision[k];
        if (d != LSLAM_DEC_NEW && d != LSLAM_DEC_IGNORE) {
            continue;
        }
        float Rn[6];
        noise(f, k, Rn);
        *logw += gauss3_ll(prm->new_chi2, sym3_det(Rn));
        if (d == LSLAM_DEC_IGNORE) {
            continue;
        }
        if (prm->localise != 0u) { /* no new landmark: it weighed as one would (above) */
            f->cnt.unmapped++;
            continue;
        }
        const int known = prm->known_association != 0u && obs[k].id != LSLAM_ID_UNKNOWN;
        if (known && lslam3_find(pt, obs[k].id) < pt->n_lm) {
            /* an id seen twice in one scan, the first starting its landmark: the second one
             * cannot be told apart from it; ignored (it weighed p0 above) */
            f->cnt.ignored++;
            continue;
        }
        /* a new landmark theta = p + z: the variant's state of it, or no room */
        const uint16_t l = pt->n_lm;
        const float m[3] = {pt->x[0] + f->z[k][0], pt->x[1] + f->z[k][1], pt->x[2] + f->z[k][2]};
        if (l < LSLAM3_MAX_LANDMARKS) {
            /* a record not yet in the dense filter, every field set (a particle's state is the
             * same bytes whatever its slot held before: copies, checkpoints) */
            pt->lm[l] = (lslam3_landmark_t){.slot = LSLAM_NONE};
        }
        if (l >= LSLAM3_MAX_LANDMARKS || start(f, pt, l, m, k) != 0) {
            f->cnt.pool_full++;
            continue;
        }
        lslam3_landmark_t *lm = &pt->lm[l];
        lm->last_seen = f->scan;
        lm->hits = 1u;
        pt->n_lm++;
        f->cnt.new_landmarks++;
        /* under known association a landmark started without an id keeps none (an id of ours
         * could be a real one's); otherwise the filter numbers them, never LSLAM_ID_UNKNOWN */
        uint32_t id = LSLAM_ID_UNKNOWN;
        if (known) {
            id = obs[k].id;
        } else if (prm->known_association == 0u) {
            id = f->next_id++;
            if (f->next_id == LSLAM_ID_UNKNOWN) {
                f->next_id = 1u;
            }
        }
        lm->id = id;
        f->as.lmid[k] = id;
    }
    lslam3_retire(f, pt);
    lslam3_tentative(f, pt);
}

void lslam3_lm_remove(lslam3_filter_t *f, lslam3_particle_t *pt, uint16_t l)
{
    LSLAM_ASSERT(l < pt->n_lm);
    if (pt->lm[l].slot != LSLAM_NONE) {
        f->variant->release(f, pt, l);
    }
    const uint16_t last = (uint16_t)(pt->n_lm - 1u);
    if (l != last) { /* the last record into the hole; its slot's reference follows */
        pt->lm[l] = pt->lm[last];
        if (pt->lm[l].slot != LSLAM_NONE) {
            pt->slot_lm[pt->lm[l].slot] = l;
        }
    }
    pt->n_lm = last;
}

/* landmark l's contradictions and last sighting (lslam_assoc_retire_tally) */
static uint8_t *retire_rec(void *ctx, uint16_t l, uint32_t *last_seen)
{
    lslam3_landmark_t *lm = &((lslam3_particle_t *)ctx)->lm[l];
    *last_seen = lm->last_seen;
    return &lm->misses;
}

void lslam3_retire(lslam3_filter_t *f, lslam3_particle_t *pt)
{
    if (f->prm.retire_misses == 0u || f->as.n_near == 0u) {
        return;
    }
    const uint16_t n_doomed = lslam_assoc_retire_tally(&f->as, f->scan, f->prm.retire_misses, retire_rec, pt);
    for (uint16_t i = 0; i < n_doomed; i++) {
        lslam3_lm_remove(f, pt, f->as.near_obs[i]);
        f->cnt.retired++;
    }
}

void lslam3_tentative(lslam3_filter_t *f, lslam3_particle_t *pt)
{
    const lslam3_params_t *prm = &f->prm;
    if (prm->promote_hits <= 1u) {
        return;
    }
    /* the view's turn only for the negative evidence (no trigonometry a scan without it) */
    const view_dir_t vd = prm->delete_misses != 0u ? view_dir(prm) : (view_dir_t){1.0f, 0.0f, 1.0f, 0.0f};
    for (uint16_t l = pt->n_lm; l-- > 0u;) { /* from the top: a removal moves a visited record down */
        lslam3_landmark_t *lm = &pt->lm[l];
        if (lslam3_lm_confirmed(f, lm)) {
            continue;
        }
        if (lm->age < 255u) {
            lm->age++;
        }
        int doomed = prm->promote_scans != 0u && lm->age >= prm->promote_scans;
        if (!doomed && prm->delete_misses != 0u && lm->last_seen != f->scan) {
            const float *q = lm->slot != LSLAM_NONE ? &pt->x[lslam3_slot_index(lm->slot)] : lm->m;
            doomed = in_view(f, pt, &vd, q) && ++lm->misses >= prm->delete_misses;
        }
        if (doomed) {
            lslam3_lm_remove(f, pt, l);
            f->cnt.deleted++;
        }
    }
}

void lslam3_record(lslam3_filter_t *f, lslam3_particle_t *pt, uint16_t l, const float m[3], const float Pdep[6],
                   uint16_t k)
{
    lslam3_landmark_t *lm = &pt->lm[l];
    memcpy(lm->m, m, sizeof(lm->m));
    for (int q = 0; q < 6; q++) {
        lm->Pdep[q] = Pdep[q];
        lm->P[q] = Pdep[q] + f->Q[k][q];
    }
    lm->slot = LSLAM_NONE;
}

int lslam3_check_records(lslam3_filter_t *f, lslam3_particle_t *pt)
{
    int ok = 1;
    for (uint16_t l = 0; l < pt->n_lm; l++) {
        lslam3_landmark_t *lm = &pt->lm[l];
        if (lm->slot != LSLAM_NONE) {
            continue;
        }
        for (int q = 0; q < 6; q++) {
            ok = ok && isfinite(lm->P[q]) && isfinite(lm->Pdep[q]) && (q >= 3 || isfinite(lm->m[q]));
        }
        for (int c = 0; c < 3; c++) {
            float *d = &lm->P[lslam_sym_index(3, c, c)];
            if (*d < 0.0f) {
                *d = 0.0f;
                f->cnt.psd_repairs++;
            }
        }
    }
    return ok ? 0 : -1;
}
