/* Filter life cycle: parameters, initialisation, input checks, the step sequence (motion,
 * per-particle observation, weights, resampling) and the read-out functions. The only file that
 * knows every variant, through the table below. */
#include <string.h>

#include "internal.h"

static const lslam_variant_t *const k_variants[LSLAM_FILTER_COUNT] = {
    &lslam_variant_lslam, &lslam_variant_lslam_exact, &lslam_variant_lslam_paper, &lslam_variant_fastslam1,
    &lslam_variant_fastslam2};

const char *lslam_filter_name(lslam_filter_kind_t k)
{
    return ((unsigned)k < LSLAM_FILTER_COUNT) ? k_variants[k]->name : "unknown";
}

lslam_status_t lslam_filter_parse(const char *name, lslam_filter_kind_t *out)
{
    if (name == NULL || out == NULL) {
        return LSLAM_ERR_ARG;
    }
    for (unsigned i = 0; i < LSLAM_FILTER_COUNT; i++) {
        if (strcmp(name, k_variants[i]->name) == 0) {
            *out = (lslam_filter_kind_t)i;
            return LSLAM_OK;
        }
    }
    return LSLAM_ERR_ARG;
}

const char *lslam_status_str(lslam_status_t s)
{
    switch (s) {
    case LSLAM_OK: return "ok";
    case LSLAM_ERR_ARG: return "bad argument";
    case LSLAM_ERR_CONFIG: return "inconsistent parameters";
    case LSLAM_ERR_NUMERIC: return "non-finite or impossible value";
    case LSLAM_ERR_TIME: return "time went backwards";
    case LSLAM_ERR_CAPACITY: return "capacity exceeded";
    case LSLAM_ERR_SINGULAR: return "matrix not positive definite";
    case LSLAM_ERR_STATE: return "filter not initialised";
    default: return "unknown status";
    }
}

size_t lslam_filter_sizeof(void)
{
    return sizeof(lslam_filter_t);
}

void lslam_params_default(lslam_params_t *prm, lslam_filter_kind_t kind)
{
    if (prm == NULL) {
        return;
    }
    memset(prm, 0, sizeof(*prm));
    prm->kind = kind;
    prm->n_particles = 20;
    prm->car = lslam_car_acfr();
    prm->sigma_v_mps = 0.7f;
    prm->sigma_steer_rad = 0.0175f;
    prm->slip_m2ps = 0.0f;
    prm->sigma_range_m = 0.1f;
    prm->sigma_bearing_rad = 0.0175f;
    prm->max_range_m = 30.0f;
    prm->fov_rad = LSLAM_PI;
    prm->known_association = 0u;
    prm->gate_chi2 = 11.8f;  /* 99.73 % of chi2 with 2 dof */
    prm->new_chi2 = 11.8f;
    prm->search_radius_m = 5.0f;
    prm->weigh_ignored = 1u;
    prm->promote_hits = 1u;
    prm->delete_misses = 0u;
    prm->evidence_margin_m = 1.0f;
    prm->resample_ess_frac = 0.75f;
    prm->active_slots = LSLAM_MAX_ACTIVE < 16 ? LSLAM_MAX_ACTIVE : 16;
    prm->active_window = 20u;
    prm->ci_w_min = 0.05f;
    prm->ci_w_max = 0.95f;
    prm->condition_translation = 1u;
    prm->ci_split = 1u;
    prm->heading_proposal = 1u;
    prm->smooth_gain_min = 1e-3f;
}

static int finite_nonneg(float v)
{
    return isfinite(v) && v >= 0.0f;
}

static lslam_status_t check_params(const lslam_params_t *p)
{
    if ((unsigned)p->kind >= LSLAM_FILTER_COUNT) {
        return LSLAM_ERR_CONFIG;
    }
    if (k_variants[p->kind]->motion == NULL) {
        return LSLAM_ERR_CONFIG; /* a variant left out of this build (LSLAM_WITH_PAPER 0) */
    }
    if (p->n_particles < 1u || p->n_particles > LSLAM_MAX_PARTICLES) {
        return LSLAM_ERR_CONFIG;
    }
    const lslam_car_t *c = &p->car;
    if (!(isfinite(c->L_m) && c->L_m > 0.1f) || !isfinite(c->a_m) || !isfinite(c->b_m) ||
        !finite_nonneg(c->H_m)) {
        return LSLAM_ERR_CONFIG;
    }
    /* the model must be defined over the whole steering range the sampler can produce */
    float g[2];
    float w;
    if (lslam_car_rates(c, 0.0f, LSLAM_MAX_STEER_RAD, g, &w, NULL) != LSLAM_OK) {
        return LSLAM_ERR_CONFIG;
    }
    if (!finite_nonneg(p->sigma_v_mps) || !finite_nonneg(p->sigma_steer_rad) || !finite_nonneg(p->slip_m2ps)) {
        return LSLAM_ERR_CONFIG;
    }
    if (!(isfinite(p->sigma_range_m) && p->sigma_range_m > 0.0f) ||
        !(isfinite(p->sigma_bearing_rad) && p->sigma_bearing_rad > 0.0f)) {
        return LSLAM_ERR_CONFIG;
    }
    if (!(isfinite(p->max_range_m) && p->max_range_m > 0.0f) ||
        !(p->fov_rad > 0.0f && p->fov_rad <= 2.0f * LSLAM_PI + 1e-6f)) {
        return LSLAM_ERR_CONFIG;
    }
    if (!(isfinite(p->gate_chi2) && p->gate_chi2 > 0.0f) || !(isfinite(p->new_chi2) && p->new_chi2 >= p->gate_chi2)) {
        return LSLAM_ERR_CONFIG;
    }
    if (!(isfinite(p->search_radius_m) && p->search_radius_m >= 0.1f && p->search_radius_m <= 1000.0f)) {
        return LSLAM_ERR_CONFIG;
    }
    if (p->promote_hits < 1u || !finite_nonneg(p->evidence_margin_m)) {
        return LSLAM_ERR_CONFIG;
    }
    if (!(p->resample_ess_frac >= 0.0f && p->resample_ess_frac <= 1.0f)) {
        return LSLAM_ERR_CONFIG;
    }
    if (p->active_slots < 1u || p->active_slots > LSLAM_MAX_ACTIVE || p->active_window < 1u) {
        return LSLAM_ERR_CONFIG;
    }
    if (!(p->ci_w_min > 0.0f && p->ci_w_min <= p->ci_w_max && p->ci_w_max < 1.0f)) {
        return LSLAM_ERR_CONFIG;
    }
    if (!finite_nonneg(p->smooth_gain_min)) {
        return LSLAM_ERR_CONFIG;
    }
    return LSLAM_OK;
}

lslam_status_t lslam_init(lslam_filter_t *f, const lslam_params_t *prm, const lslam_pose_t *start,
                          uint64_t seed)
{
    if (f == NULL || prm == NULL || start == NULL) {
        return LSLAM_ERR_ARG;
    }
    if (!isfinite(start->x_m) || !isfinite(start->y_m) || !isfinite(start->phi_rad)) {
        return LSLAM_ERR_NUMERIC;
    }
    const lslam_status_t st = check_params(prm);
    if (st != LSLAM_OK) {
        return st;
    }
    f->prm = *prm;
    f->variant = k_variants[prm->kind];
    lslam_rng_seed(&f->rng, seed);
    f->t_us = INT64_MIN;
    f->v_mps = 0.0f;
    f->steer_rad = 0.0f;
    f->have_control = 0u;
    f->scan = 0u;
    f->grid_inv_cell = 1.0f / prm->search_radius_m;
    f->next_id = 1u;
    f->n_last_obs = 0u;
    memset(&f->cnt, 0, sizeof(f->cnt));
    const uint16_t slots = f->variant->slots(prm);
    f->dense_stride = (uint16_t)(3u + 2u * slots); /* one spare row: the proposal's heading */
    for (uint16_t i = 0; i < prm->n_particles; i++) {
        lslam_particle_t *pt = &f->particle[i];
        pt->pose[0] = start->x_m;
        pt->pose[1] = start->y_m;
        pt->pose[2] = wrap_pi(start->phi_rad);
        memset(pt->Ppose, 0, sizeof(pt->Ppose));
        memset(pt->hp, 0, sizeof(pt->hp));
        pt->n_lm = 0u;
        pt->n_active = 0u;
        pt->n_tent = 0u;
        pt->cum_u[0] = pt->cum_u[1] = 0.0f;
        pt->cum_q[0] = pt->cum_q[1] = pt->cum_q[2] = 0.0f;
        lslam_grid_reset(pt);
        pt->x[0] = start->x_m;
        pt->x[1] = start->y_m;
        pt->P[0] = pt->P[1] = 0.0f;
        pt->P[f->dense_stride] = pt->P[f->dense_stride + 1u] = 0.0f;
#if LSLAM_WITH_PAPER
        pt->track_head = 0u;
        pt->track_len = 0u;
#endif
    }
    lslam_pf_reset(&f->pf, prm->n_particles);
    f->initialised = 1u;
    return LSLAM_OK;
}

static lslam_status_t check_time(lslam_filter_t *f, int64_t t_us)
{
    if (t_us < f->t_us) {
        f->cnt.rejected_inputs++;
        return LSLAM_ERR_TIME;
    }
    return LSLAM_OK;
}

/* integrate the held control from the filter time to t_us, one motion step per particle; with
 * phi_given the heading at t_us is given instead of sampled */
static void advance(lslam_filter_t *f, int64_t t_us, const float *phi_given)
{
    if (f->have_control != 0u && t_us > f->t_us) {
        const float dt = (float)(t_us - f->t_us) * 1e-6f;
        for (uint16_t i = 0; i < f->prm.n_particles; i++) {
            f->variant->motion(f, &f->particle[i], dt, phi_given);
        }
    }
    if (phi_given != NULL) {
        for (uint16_t i = 0; i < f->prm.n_particles; i++) {
            f->particle[i].pose[2] = wrap_pi(*phi_given);
        }
    }
    f->t_us = t_us;
}

static lslam_status_t control(lslam_filter_t *f, int64_t t_us, float v_mps, float steer_rad,
                              const float *phi_given)
{
    if (f == NULL) {
        return LSLAM_ERR_ARG;
    }
    if (f->initialised == 0u) {
        return LSLAM_ERR_STATE;
    }
    if (!isfinite(v_mps) || !(fabsf(steer_rad) <= LSLAM_MAX_STEER_RAD) ||
        (phi_given != NULL && !isfinite(*phi_given))) {
        f->cnt.rejected_inputs++;
        return LSLAM_ERR_NUMERIC;
    }
    const lslam_status_t st = check_time(f, t_us);
    if (st != LSLAM_OK) {
        return st;
    }
    advance(f, t_us, phi_given);
    f->v_mps = v_mps;
    f->steer_rad = steer_rad;
    f->have_control = 1u;
    f->cnt.controls++;
    return LSLAM_OK;
}

lslam_status_t lslam_control(lslam_filter_t *f, int64_t t_us, float v_mps, float steer_rad)
{
    return control(f, t_us, v_mps, steer_rad, NULL);
}

lslam_status_t lslam_control_aided(lslam_filter_t *f, int64_t t_us, float v_mps, float steer_rad, float phi_rad)
{
    return control(f, t_us, v_mps, steer_rad, &phi_rad);
}

static void particle_copy(const lslam_filter_t *f, lslam_particle_t *dst, const lslam_particle_t *src);

/* resampling's copy of particle src into dst: the state and its history of the last step */
static void copy_particle(void *ctx, uint16_t dst, uint16_t src)
{
    lslam_filter_t *f = ctx;
    particle_copy(f, &f->particle[dst], &f->particle[src]);
    memcpy(f->obs_lm[dst], f->obs_lm[src], sizeof(f->obs_lm[0][0]) * f->n_last_obs);
}

lslam_status_t lslam_observe(lslam_filter_t *f, int64_t t_us, const lslam_obs_t *obs, uint16_t n,
                             lslam_step_report_t *rep)
{
    if (f == NULL || (obs == NULL && n > 0u)) {
        return LSLAM_ERR_ARG;
    }
    if (f->initialised == 0u) {
        return LSLAM_ERR_STATE;
    }
    if (n > LSLAM_MAX_OBS) {
        f->cnt.rejected_inputs++;
        return LSLAM_ERR_CAPACITY;
    }
    for (uint16_t k = 0; k < n; k++) {
        const float r = obs[k].range_m;
        const float b = obs[k].bearing_rad;
        if (!(isfinite(r) && r > 0.0f) || !(fabsf(b) <= LSLAM_PI + 1e-6f)) {
            f->cnt.rejected_inputs++;
            return LSLAM_ERR_NUMERIC;
        }
    }
    const lslam_status_t st = check_time(f, t_us);
    if (st != LSLAM_OK) {
        return st;
    }
    advance(f, t_us, NULL);
    f->scan++;
    f->cnt.scans++;
    lslam_scratch_t *sc = &f->scratch;
    for (uint16_t k = 0; k < n; k++) {
        sc->rb[k][0] = obs[k].range_m;
        sc->rb[k][1] = obs[k].bearing_rad;
        if (obs[k].range_m > f->prm.max_range_m) {
            f->cnt.out_of_range++;
        }
    }
    const uint32_t m0 = f->cnt.matched;
    const uint32_t n0 = f->cnt.new_landmarks;
    const uint32_t i0 = f->cnt.ignored;
    const uint16_t np = f->prm.n_particles;
    f->n_last_obs = n;
    for (uint16_t i = 0; i < np; i++) {
        lslam_particle_t *pt = &f->particle[i];
        f->pf.parent[i] = i;
        for (uint16_t k = 0; k < n; k++) {
            f->obs_lm[i][k] = LSLAM_ID_UNKNOWN;
        }
        if (!(f->pf.logw[i] > -INFINITY)) {
            continue; /* a faulted particle waits for resampling */
        }
        f->variant->observe(f, pt, &f->pf.logw[i], obs, n);
        for (uint16_t k = 0; k < n; k++) {
            const uint8_t d = sc->as.decision[k];
            if (d == DEC_MATCH || d == DEC_NEW) {
                f->obs_lm[i][k] = sc->as.lmid[k];
            }
        }
    }
    /* weights relative to the best particle; effective sample size */
    int all_faulted;
    const float ess = lslam_pf_normalise(&f->pf, &all_faulted);
    if (all_faulted) {
        f->cnt.weight_resets++;
    }
    uint8_t resampled = 0u;
    if (ess < f->prm.resample_ess_frac * (float)np) {
        lslam_pf_resample(&f->pf, &f->rng, copy_particle, f);
        f->cnt.resamples++;
        resampled = 1u;
    }
    if (rep != NULL) {
        rep->n_obs = n;
        rep->resampled = resampled;
        rep->ess = ess;
        rep->matched = f->cnt.matched - m0;
        rep->new_landmarks = f->cnt.new_landmarks - n0;
        rep->ignored = f->cnt.ignored - i0;
    }
    return LSLAM_OK;
}

/* copy the used part of particle src to dst (no aliasing: every buffer is inside the particle) */
static void particle_copy(const lslam_filter_t *f, lslam_particle_t *dst, const lslam_particle_t *src)
{
    if (dst == src) {
        return;
    }
    memcpy(dst->pose, src->pose, sizeof(dst->pose));
    memcpy(dst->Ppose, src->Ppose, sizeof(dst->Ppose));
    memcpy(dst->hp, src->hp, sizeof(dst->hp));
    dst->n_lm = src->n_lm;
    dst->n_active = src->n_active;
    dst->n_tent = src->n_tent;
    memcpy(dst->cum_u, src->cum_u, sizeof(dst->cum_u));
    memcpy(dst->cum_q, src->cum_q, sizeof(dst->cum_q));
    memcpy(dst->grid, src->grid, sizeof(dst->grid));
    memcpy(dst->tent, src->tent, sizeof(dst->tent[0]) * src->n_tent);
    memcpy(dst->slot_lm, src->slot_lm, sizeof(dst->slot_lm[0]) * src->n_active);
    memcpy(dst->lm, src->lm, sizeof(dst->lm[0]) * src->n_lm);
    const size_t n = 2u + 2u * (size_t)src->n_active;
    memcpy(dst->x, src->x, sizeof(float) * n);
    memcpy(dst->P, src->P, sizeof(float) * n * f->dense_stride);
    if (f->variant->copy_extra != NULL) {
        f->variant->copy_extra(dst, src);
    }
}

lslam_status_t lslam_particle_pose(const lslam_filter_t *f, uint16_t particle, lslam_pose_t *out)
{
    if (f == NULL || out == NULL || f->initialised == 0u || particle >= f->prm.n_particles) {
        return LSLAM_ERR_ARG;
    }
    const lslam_particle_t *pt = &f->particle[particle];
    out->x_m = pt->pose[0];
    out->y_m = pt->pose[1];
    out->phi_rad = pt->pose[2];
    return LSLAM_OK;
}

uint16_t lslam_particle_parent(const lslam_filter_t *f, uint16_t particle)
{
    if (f == NULL || f->initialised == 0u || particle >= f->prm.n_particles) {
        return LSLAM_NONE;
    }
    return f->pf.parent[particle];
}

uint32_t lslam_obs_landmark(const lslam_filter_t *f, uint16_t particle, uint16_t k)
{
    if (f == NULL || f->initialised == 0u || particle >= f->prm.n_particles || k >= f->n_last_obs) {
        return LSLAM_ID_UNKNOWN;
    }
    return f->obs_lm[particle][k];
}

lslam_status_t lslam_particle_pos_cov(const lslam_filter_t *f, uint16_t particle, float cov[3])
{
    if (f == NULL || cov == NULL || f->initialised == 0u || particle >= f->prm.n_particles) {
        return LSLAM_ERR_ARG;
    }
    f->variant->pos_cov(f, &f->particle[particle], cov);
    return LSLAM_OK;
}

lslam_status_t lslam_estimate(const lslam_filter_t *f, lslam_pose_t *mean, float cov[3])
{
    if (f == NULL || mean == NULL) {
        return LSLAM_ERR_ARG;
    }
    if (f->initialised == 0u) {
        return LSLAM_ERR_STATE;
    }
    const uint16_t np = f->prm.n_particles;
    float sw = 0.0f;
    float mx = 0.0f;
    float my = 0.0f;
    float sc = 0.0f;
    float ss = 0.0f;
    /* weights relative to the largest log weight (it is 0 after a step, not between steps) */
    const float lmax = lslam_pf_max_logw(&f->pf);
    for (uint16_t i = 0; i < np; i++) {
        const lslam_particle_t *pt = &f->particle[i];
        const float w = expf(f->pf.logw[i] - lmax);
        sw += w;
        mx += w * pt->pose[0];
        my += w * pt->pose[1];
        sc += w * cosf(pt->pose[2]);
        ss += w * sinf(pt->pose[2]);
    }
    if (!(sw > 0.0f)) {
        return LSLAM_ERR_NUMERIC;
    }
    mx /= sw;
    my /= sw;
    mean->x_m = mx;
    mean->y_m = my;
    mean->phi_rad = atan2f(ss, sc);
    if (cov != NULL) {
        float c[3] = {0.0f, 0.0f, 0.0f};
        for (uint16_t i = 0; i < np; i++) {
            const lslam_particle_t *pt = &f->particle[i];
            const float w = expf(f->pf.logw[i] - lmax) / sw;
            float pc[3];
            f->variant->pos_cov(f, pt, pc);
            const float dx = pt->pose[0] - mx;
            const float dy = pt->pose[1] - my;
            c[0] += w * (pc[0] + dx * dx);
            c[1] += w * (pc[1] + dx * dy);
            c[2] += w * (pc[2] + dy * dy);
        }
        cov[0] = c[0];
        cov[1] = c[1];
        cov[2] = c[2];
    }
    return LSLAM_OK;
}

uint16_t lslam_best_particle(const lslam_filter_t *f)
{
    if (f == NULL || f->initialised == 0u) {
        return 0;
    }
    return lslam_pf_best(&f->pf);
}

uint16_t lslam_landmark_count(const lslam_filter_t *f, uint16_t particle)
{
    if (f == NULL || f->initialised == 0u || particle >= f->prm.n_particles) {
        return 0;
    }
    return f->particle[particle].n_lm;
}

lslam_status_t lslam_landmark_get(const lslam_filter_t *f, uint16_t particle, uint16_t i,
                                  lslam_landmark_est_t *out)
{
    if (f == NULL || out == NULL || f->initialised == 0u || particle >= f->prm.n_particles) {
        return LSLAM_ERR_ARG;
    }
    const lslam_particle_t *pt = &f->particle[particle];
    if (i >= pt->n_lm) {
        return LSLAM_ERR_ARG;
    }
    const lslam_landmark_t *lm = &pt->lm[i];
    if (lm->slot != LSLAM_NONE) {
        const uint16_t st = f->dense_stride;
        const uint16_t a = (uint16_t)(2u + 2u * lm->slot);
        out->m[0] = pt->x[a];
        out->m[1] = pt->x[a + 1u];
        out->P[0] = pt->P[(size_t)a * st + a];
        out->P[1] = pt->P[(size_t)a * st + a + 1u];
        out->P[2] = pt->P[(size_t)(a + 1u) * st + a + 1u];
        out->active = 1u;
    } else {
        out->m[0] = lm->m[0];
        out->m[1] = lm->m[1];
        out->P[0] = lm->P[0];
        out->P[1] = lm->P[1];
        out->P[2] = lm->P[2];
        out->active = 0u;
    }
    out->id = lm->id;
    out->confirmed = lm->confirmed;
    return LSLAM_OK;
}
