/* Filter life cycle: parameters, initialisation, input checks, the step sequence (motion,
 * per-particle observation, weights, resampling) and the read-out functions. The only file that
 * knows every variant, through the table below. */
#include <string.h>

#include "check.h"
#include "clock.h"
#include "densekf.h"
#include "internal.h"
#include "spread.h"

/* index widths against the capacities (config.h range-checks each capacity alone) */
_Static_assert(LSLAM_MAX_LANDMARKS < LSLAM_NONE, "landmark indices are uint16_t with LSLAM_NONE as the sentinel");
_Static_assert(LSLAM_MAX_PARTICLES < LSLAM_NONE, "particle indices are uint16_t with LSLAM_NONE as the sentinel");
_Static_assert(LSLAM_MAX_ACTIVE < LSLAM_NONE, "dense slot indices are uint16_t with LSLAM_NONE as the sentinel");
_Static_assert(LSLAM_DENSE_DIM <= UINT16_MAX, "the dense stride is uint16_t");
_Static_assert((uint32_t)LSLAM_MAX_OBS * LSLAM_MAX_CANDIDATES <= UINT16_MAX, "candidate pairs are counted in uint16_t");
_Static_assert(LSLAM_MAX_OBS <= UINT16_MAX && LSLAM_MAX_TENTATIVE <= UINT16_MAX, "counts are uint16_t");
_Static_assert(LSLAM_SMOOTH_WINDOW <= UINT16_MAX && LSLAM_SMOOTH_OBS <= LSLAM_MAX_OBS, "smoothing ring indices");
_Static_assert(LSLAM_GRID_BUCKETS <= 65536, "grid bucket heads are uint16_t landmark indices");

static const lslam_variant_t *const k_variants[LSLAM_FILTER_COUNT] = {
    &lslam_variant_lslam, &lslam_variant_lslam_exact, &lslam_variant_lslam_paper, &lslam_variant_fastslam1,
    &lslam_variant_fastslam2};

static const char *kind_name(unsigned k)
{
    return k < LSLAM_FILTER_COUNT ? k_variants[k]->name : "unknown";
}

const char *lslam_filter_name(lslam_filter_kind_t k)
{
    return kind_name((unsigned)k);
}

lslam_status_t lslam_filter_parse(const char *name, lslam_filter_kind_t *out)
{
    unsigned k = 0;
    const lslam_status_t st = lslam_kind_parse(name, kind_name, LSLAM_FILTER_COUNT, &k);
    if (st == LSLAM_OK && out != NULL) {
        *out = (lslam_filter_kind_t)k;
    }
    return out != NULL ? st : LSLAM_ERR_ARG;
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
    case LSLAM_ERR_LIMIT: return "value beyond its physical limit";
    case LSLAM_ERR_BUILD: return "compiled with other capacities than the library (config.h)";
    case LSLAM_ERR_DUPLICATE: return "the same sample again";
    default: return "unknown status";
    }
}

const lslam_counters_t *lslam_counters(const lslam_filter_t *f)
{
    return f == NULL ? NULL : &f->cnt;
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
    prm->vehicle = lslam_car_acfr();
    prm->sigma_v_mps = 0.7f;
    prm->sigma_steer_rad = 0.0175f;
    prm->sigma_omega_rps = 0.0175f;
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
    prm->promote_scans = 40u;
    prm->evidence_margin_m = 1.0f;
    prm->p_detect = 0.0f;
    prm->p_redetect = 0.0f;
    prm->retire_misses = 0u;
    prm->retire_chi2 = 30.0f;
    prm->band_new_scans = 0u;
    prm->band_new_sep_m = 0.5f;
    prm->resample_ess_frac = 0.75f;
    prm->active_slots = LSLAM_MAX_ACTIVE < 16 ? LSLAM_MAX_ACTIVE : 16;
    prm->active_window = 20u;
    prm->ci_w_min = 0.05f;
    prm->ci_w_max = 0.95f;
    prm->condition_translation = 1u;
    prm->ci_split = 1u;
    prm->heading_proposal = 1u;
    prm->smooth_gain_min = 1e-3f;
    prm->max_speed_mps = 50.0f;
    prm->max_steer_rad = LSLAM_MAX_STEER_RAD;
    prm->max_yaw_rate_rps = 10.0f;
    prm->max_obs_range_m = 1000.0f;
    prm->min_obs_range_m = 0.01f;
    prm->max_gap_ms = 1000u;
}

#define NEED(field, v, lo, hi, lo_open, hi_open) LSLAM_NEED(e, field, v, lo, hi, lo_open, hi_open)

lslam_status_t lslam_params_check(const lslam_params_t *p, lslam_param_error_t *e)
{
    if (lslam_check_start(p, e) != LSLAM_OK) {
        return LSLAM_ERR_ARG;
    }
    LSLAM_NEED_KIND(e, p->kind, k_variants[p->kind]->motion != NULL, "this filter is not built in (LSLAM_WITH_PAPER 0)");
    NEED("n_particles", p->n_particles, 1.0f, (float)LSLAM_MAX_PARTICLES, 0, 0);
    const lslam_vehicle_t *c = &p->vehicle;
    NEED("vehicle.motion", c->motion, 0.0f, (float)LSLAM_MOTION_RATE, 0, 0);
    NEED("vehicle.a_m", c->a_m, -LSLAM_FLT_MAX, LSLAM_FLT_MAX, 0, 0);
    NEED("vehicle.b_m", c->b_m, -LSLAM_FLT_MAX, LSLAM_FLT_MAX, 0, 0);
    if (c->motion == LSLAM_MOTION_CAR) {
        NEED("vehicle.L_m", c->L_m, 0.1f, LSLAM_FLT_MAX, 1, 0);
        /* the model must be defined over the whole steering range the sampler can produce:
         * 1 - tan(LSLAM_MAX_STEER_RAD) H / L > 0.05 */
        float g[2];
        float w;
        if (!(c->H_m >= 0.0f) || lslam_car_rates(c, 0.0f, LSLAM_MAX_STEER_RAD, g, &w, NULL) != LSLAM_OK) {
            return lslam_refuse(e, "vehicle.H_m", c->H_m, 0.0f, 0.95f * c->L_m / tanf(LSLAM_MAX_STEER_RAD), 0, 1,
                          "the encoder wheel offset must keep the car model defined at full steering");
        }
    }
    NEED("sigma_v_mps", p->sigma_v_mps, 0.0f, LSLAM_FLT_MAX, 0, 0);
    NEED("sigma_steer_rad", p->sigma_steer_rad, 0.0f, LSLAM_FLT_MAX, 0, 0);
    NEED("sigma_omega_rps", p->sigma_omega_rps, 0.0f, LSLAM_FLT_MAX, 0, 0);
    NEED("slip_m2ps", p->slip_m2ps, 0.0f, LSLAM_FLT_MAX, 0, 0);
    NEED("sigma_range_m", p->sigma_range_m, 0.0f, LSLAM_FLT_MAX, 1, 0);
    NEED("sigma_bearing_rad", p->sigma_bearing_rad, 0.0f, LSLAM_FLT_MAX, 1, 0);
    NEED("max_range_m", p->max_range_m, 0.0f, LSLAM_FLT_MAX, 1, 0);
    NEED("fov_rad", p->fov_rad, 0.0f, 2.0f * LSLAM_PI + 1e-6f, 1, 0);
    NEED("gate_chi2", p->gate_chi2, 0.0f, LSLAM_FLT_MAX, 1, 0);
    NEED("new_chi2", p->new_chi2, p->gate_chi2, LSLAM_FLT_MAX, 0, 0);
    NEED("search_radius_m", p->search_radius_m, 0.1f, 1000.0f, 0, 0);
    NEED("max_updates", p->max_updates, 0.0f, (float)LSLAM_MAX_OBS, 0, 0);
    NEED("promote_hits", p->promote_hits, 1.0f, 255.0f, 0, 0);
    NEED("joint_compat", p->joint_compat, 0.0f, 2.0f, 0, 0);
    NEED("evidence_margin_m", p->evidence_margin_m, 0.0f, LSLAM_FLT_MAX, 0, 0);
    NEED("p_detect", p->p_detect, 0.0f, 1.0f, 0, 1);
    NEED("p_redetect", p->p_redetect, 0.0f, 1.0f, 0, 1);
    NEED("retire_chi2", p->retire_chi2, 0.0f, LSLAM_FLT_MAX, 1, 0);
    NEED("band_new_sep_m", p->band_new_sep_m, 0.0f, LSLAM_FLT_MAX, 0, 0);
    NEED("resample_ess_frac", p->resample_ess_frac, 0.0f, 1.0f, 0, 0);
    NEED("active_slots", p->active_slots, 1.0f, (float)LSLAM_MAX_ACTIVE, 0, 0);
    NEED("active_window", p->active_window, 1.0f, 65535.0f, 0, 0);
    NEED("ci_w_max", p->ci_w_max, 0.0f, 1.0f, 1, 1);
    NEED("ci_w_min", p->ci_w_min, 0.0f, p->ci_w_max, 1, 0);
    NEED("smooth_gain_min", p->smooth_gain_min, 0.0f, LSLAM_FLT_MAX, 0, 0);
    NEED("max_speed_mps", p->max_speed_mps, 0.0f, LSLAM_FLT_MAX, 1, 0);
    NEED("max_steer_rad", p->max_steer_rad, 0.0f, LSLAM_MAX_STEER_RAD, 1, 0);
    NEED("max_yaw_rate_rps", p->max_yaw_rate_rps, 0.0f, LSLAM_FLT_MAX, 1, 0);
    NEED("standstill_mps", p->standstill_mps, 0.0f, p->max_speed_mps, 0, 0);
    NEED("standstill_rps", p->standstill_rps, 0.0f, p->max_yaw_rate_rps, 0, 0);
    NEED("max_obs_range_m", p->max_obs_range_m, 0.0f, LSLAM_FLT_MAX, 1, 0);
    NEED("min_obs_range_m", p->min_obs_range_m, 0.0f, p->max_obs_range_m, 0, 1);
    NEED("max_gap_ms", p->max_gap_ms, 1.0f, 3600000.0f, 0, 0);
    return LSLAM_OK;
}

#undef NEED

uint32_t lslam_build_key(void)
{
    return LSLAM_BUILD_KEY;
}

const lslam_variant_t *lslam_variant_of(lslam_filter_kind_t kind)
{
    return k_variants[kind];
}

lslam_status_t lslam_init_build(lslam_filter_t *f, const lslam_params_t *prm, const lslam_pose_t *start,
                                uint64_t seed, uint32_t build_key, size_t filter_bytes)
{
    if (build_key != LSLAM_BUILD_KEY || filter_bytes != sizeof(lslam_filter_t)) {
        return LSLAM_ERR_BUILD;
    }
    if (f == NULL || prm == NULL || start == NULL) {
        return LSLAM_ERR_ARG;
    }
    if (!isfinite(start->x_m) || !isfinite(start->y_m) || !isfinite(start->phi_rad)) {
        return LSLAM_ERR_NUMERIC;
    }
    const lslam_status_t st = lslam_params_check(prm, NULL);
    if (st != LSLAM_OK) {
        return st;
    }
    f->prm = *prm;
    f->variant = k_variants[prm->kind];
    lslam_rng_seed(&f->rng, seed);
    f->t_us = INT64_MIN;
    f->v_mps = 0.0f;
    f->u1 = 0.0f;
    f->have_control = 0u;
    f->scan = 0u;
    f->grid_inv_cell = 1.0f / prm->search_radius_m;
    f->next_id = 1u;
    f->n_last_obs = 0u;
    memset(&f->cnt, 0, sizeof(f->cnt));
    memset(&f->ival, 0, sizeof(f->ival));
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
        LSLAM_DKF(pt->P, f->dense_stride, 0, 0) = 0.0f;
        LSLAM_DKF(pt->P, f->dense_stride, 0, 1) = 0.0f;
        LSLAM_DKF(pt->P, f->dense_stride, 1, 1) = 0.0f;
#if LSLAM_WITH_PAPER
        pt->track_head = 0u;
        pt->track_len = 0u;
#endif
    }
    lslam_pf_reset(&f->pf, prm->n_particles);
    f->initialised = 1u;
    return LSLAM_OK;
}

lslam_status_t lslam_spread(lslam_filter_t *f, const float lo[3], const float hi[3])
{
    if (f == NULL || lo == NULL || hi == NULL) {
        return LSLAM_ERR_ARG;
    }
    if (f->initialised == 0u || f->scan != 0u) {
        return LSLAM_ERR_STATE;
    }
    if (!lslam_spread_bounds_ok(lo, hi, 3)) {
        return LSLAM_ERR_NUMERIC;
    }
    lslam_flush_motion(f);
    /* where the filter keeps the position as a Gaussian given the heading (L-SLAM's linear part,
     * FastSLAM 2.0's pose), each particle's covers its cell of the region: the n particles split
     * (x, y, heading) into equal cells, one of side n^(-1/3) of the region's a particle, its
     * position's variance that of a uniform draw over the cell (docs/maps.md) */
    const float c2 = lslam_spread_cell(f->prm.n_particles, 3) * lslam_spread_cell(f->prm.n_particles, 3);
    for (uint16_t i = 0; i < f->prm.n_particles; i++) {
        lslam_particle_t *pt = &f->particle[i];
        const float phi = wrap_pi(pt->pose[2] + lslam_spread_turn(&f->rng, lo[2], hi[2]));
        const float x = lslam_spread_draw(&f->rng, lo[0], hi[0]);
        const float y = lslam_spread_draw(&f->rng, lo[1], hi[1]);
        if (f->variant->gauss_get != NULL) {
            float pose[3], P[3], h[3];
            f->variant->gauss_get(f, pt, pose, P, h);
            const float drawn[3] = {x, y, phi};
            const float cell[3] = {c2 * lslam_spread_var(lo[0], hi[0]), 0.0f, c2 * lslam_spread_var(lo[1], hi[1])};
            f->variant->gauss_set(f, pt, drawn, cell, h);
        } else {
            pt->pose[0] = pt->x[0] = x;
            pt->pose[1] = pt->x[1] = y;
            pt->pose[2] = phi;
        }
    }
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

/* an interval applied to one particle's pose Gaussian (the variant's gauss_get/set) */
static void interval_to_particle(lslam_filter_t *f, lslam_particle_t *pt, const lslam_interval_t *iv)
{
    float pose[3];
    float P[3];
    float h[3];
    f->variant->gauss_get(f, pt, pose, P, h);
    lslam_interval_apply(iv, pose, P, h);
    f->variant->gauss_set(f, pt, pose, P, h);
}

/* the pre-integrated odometry applied to every particle (before a scan, a given heading, or a
 * motion step of another kind) */
void lslam_flush_motion(lslam_filter_t *f)
{
    if (f->ival.n == 0u) {
        return;
    }
    for (uint16_t i = 0; i < f->prm.n_particles; i++) {
        interval_to_particle(f, &f->particle[i], &f->ival);
    }
    memset(&f->ival, 0, sizeof(f->ival));
}

/* integrate the held control from the filter time to t_us: once for every particle when the
 * variant pre-integrates (the heading proposal's interval, docs/algorithm.md section 3c), else
 * one motion step per particle; with phi_given the heading at t_us is given instead of sampled */
static void advance(lslam_filter_t *f, int64_t t_us, const float *phi_given)
{
    const int pre = f->variant->pre_integrates != NULL && f->variant->pre_integrates(&f->prm) && phi_given == NULL;
    if (!pre) {
        lslam_flush_motion(f);
    }
    /* standing: the held control within the standstill bounds - nothing moves, no noise */
    const int rate = f->prm.vehicle.motion == LSLAM_MOTION_RATE;
    const int standing = f->prm.standstill_mps > 0.0f && fabsf(f->v_mps) <= f->prm.standstill_mps &&
                         (!rate || fabsf(f->u1) <= f->prm.standstill_rps);
    if (standing && f->have_control != 0u && t_us > f->t_us) {
        f->cnt.standstill++;
    } else if (f->have_control != 0u && t_us > f->t_us) {
        const float dt = lslam_interval_s(f->t_us, t_us, f->prm.max_gap_ms, &f->cnt.time_gaps);
        if (pre) {
            lslam_interval_add(&f->prm, &f->ival, dt, f->v_mps, f->u1);
        } else {
            for (uint16_t i = 0; i < f->prm.n_particles; i++) {
                f->variant->motion(f, &f->particle[i], dt, phi_given);
            }
        }
    }
    if (phi_given != NULL) {
        for (uint16_t i = 0; i < f->prm.n_particles; i++) {
            f->particle[i].pose[2] = wrap_pi(*phi_given);
        }
    }
    f->t_us = t_us;
}

/* refuse a time before the filter's; else integrate the motion up to it */
static lslam_status_t begin_step(lslam_filter_t *f, int64_t t_us, const float *phi_given)
{
    const lslam_status_t st = check_time(f, t_us);
    if (st == LSLAM_OK) {
        advance(f, t_us, phi_given);
    }
    return st;
}

static lslam_status_t control(lslam_filter_t *f, int64_t t_us, float v_mps, float u1, const float *phi_given)
{
    if (f == NULL) {
        return LSLAM_ERR_ARG;
    }
    if (f->initialised == 0u) {
        return LSLAM_ERR_STATE;
    }
    if (!isfinite(v_mps) || !isfinite(u1) || (phi_given != NULL && !isfinite(*phi_given))) {
        f->cnt.rejected_inputs++;
        return LSLAM_ERR_NUMERIC;
    }
    const float max_u1 = f->prm.vehicle.motion == LSLAM_MOTION_RATE ? f->prm.max_yaw_rate_rps : f->prm.max_steer_rad;
    if (!(fabsf(v_mps) <= f->prm.max_speed_mps) || !(fabsf(u1) <= max_u1)) {
        f->cnt.rejected_inputs++;
        f->cnt.out_of_limits++;
        return LSLAM_ERR_LIMIT;
    }
    const lslam_status_t st = begin_step(f, t_us, phi_given);
    if (st != LSLAM_OK) {
        return st;
    }
    f->v_mps = v_mps;
    f->u1 = u1;
    f->have_control = 1u;
    f->cnt.controls++;
    return LSLAM_OK;
}

lslam_status_t lslam_control(lslam_filter_t *f, int64_t t_us, float v_mps, float u1)
{
    return control(f, t_us, v_mps, u1, NULL);
}

lslam_status_t lslam_control_aided(lslam_filter_t *f, int64_t t_us, float v_mps, float u1, float phi_rad)
{
    return control(f, t_us, v_mps, u1, &phi_rad);
}

static void particle_copy(const lslam_filter_t *f, lslam_particle_t *dst, const lslam_particle_t *src);

/* resampling's copy of particle src into dst (internal.h) */
void lslam_particle_copy(lslam_filter_t *f, uint16_t dst, uint16_t src)
{
    particle_copy(f, &f->particle[dst], &f->particle[src]);
    memcpy(f->obs_lm[dst], f->obs_lm[src], sizeof(f->obs_lm[0][0]) * f->n_last_obs);
}

/* the particle set's step (lslam_pf_step) over one scan */
typedef struct {
    lslam_filter_t *f;
    const lslam_obs_t *obs;
    uint16_t n;
} step_ctx_t;

/* one particle's scan and its record of what each observation became */
static void step_observe(void *ctx, uint16_t i, float *logw, int live)
{
    const step_ctx_t *c = ctx;
    lslam_filter_t *f = c->f;
    for (uint16_t k = 0; k < c->n; k++) {
        f->obs_lm[i][k] = LSLAM_ID_UNKNOWN;
    }
    if (!live) {
        return; /* a faulted particle waits for resampling */
    }
    f->variant->observe(f, &f->particle[i], logw, c->obs, c->n);
    const lslam_scratch_t *sc = &f->scratch;
    for (uint16_t k = 0; k < c->n; k++) {
        const uint8_t d = sc->as.decision[k];
        if (d == DEC_MATCH || d == DEC_NEW) {
            f->obs_lm[i][k] = sc->as.lmid[k];
        }
    }
}

static void step_copy(void *ctx, uint16_t dst, uint16_t src)
{
    lslam_particle_copy(((step_ctx_t *)ctx)->f, dst, src);
}

lslam_status_t lslam_observe(lslam_filter_t *f, int64_t t_us, const lslam_obs_t *obs, uint16_t n,
                             lslam_step_report_t *rep)
{
    if (f == NULL) {
        return LSLAM_ERR_ARG;
    }
    const lslam_status_t args = lslam_pf_scan_args(f->initialised, obs, n, LSLAM_MAX_OBS, &f->cnt.rejected_inputs);
    if (args != LSLAM_OK) {
        return args;
    }
    for (uint16_t k = 0; k < n; k++) {
        const float r = obs[k].range_m;
        const float b = obs[k].bearing_rad;
        if (!(isfinite(r) && r > 0.0f) || !(fabsf(b) <= LSLAM_PI + 1e-6f)) {
            f->cnt.rejected_inputs++;
            return LSLAM_ERR_NUMERIC;
        }
    }
    /* what the sensor cannot have seen: beyond its reach, outside its field of view by more than
     * 5 sigma of the bearing noise */
    const float half_fov = 0.5f * f->prm.fov_rad + 5.0f * f->prm.sigma_bearing_rad + 1e-4f;
    for (uint16_t k = 0; k < n; k++) {
        if (obs[k].range_m > f->prm.max_obs_range_m || obs[k].range_m < f->prm.min_obs_range_m ||
            fabsf(obs[k].bearing_rad) > half_fov) {
            f->cnt.rejected_inputs++;
            f->cnt.out_of_limits++;
            return LSLAM_ERR_LIMIT;
        }
    }
    const lslam_counters_t c0 = f->cnt;
    const lslam_status_t st = begin_step(f, t_us, NULL);
    if (st != LSLAM_OK) {
        return st;
    }
    lslam_flush_motion(f);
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
    f->n_last_obs = n;
    step_ctx_t ctx = {f, obs, n};
    int all_faulted;
    float ess;
    const uint8_t resampled = (uint8_t)lslam_pf_step(&f->pf, &f->rng, step_observe, step_copy, &ctx,
                                                     f->prm.resample_ess_frac, &f->cnt.numeric_faults, &all_faulted,
                                                     &ess);
    if (all_faulted) {
        f->cnt.weight_resets++;
    }
    if (resampled) {
        f->cnt.resamples++;
    }
    if (rep != NULL) {
        LSLAM_STEP_REPORT(rep, &f->cnt, &c0, n, resampled, ess,
                          f->cnt.out_of_range != c0.out_of_range ? LSLAM_STEP_OUT_OF_RANGE : 0u);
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
    memcpy(dst->P, src->P, sizeof(float) * lslam_dkf_rows_size(f->dense_stride, (uint16_t)n));
    if (f->variant->copy_extra != NULL) {
        f->variant->copy_extra(dst, src);
    }
}

/* a particle's pose and position covariance now: with the pre-integrated odometry not yet
 * applied to it (between scans) applied to copies */
static void particle_now(const lslam_filter_t *f, const lslam_particle_t *pt, float pose[3], float cov[3])
{
    if (f->ival.n != 0u) {
        float h[3];
        f->variant->gauss_get(f, pt, pose, cov, h);
        lslam_interval_apply(&f->ival, pose, cov, h);
        return;
    }
    pose[0] = pt->pose[0];
    pose[1] = pt->pose[1];
    pose[2] = pt->pose[2];
    f->variant->pos_cov(f, pt, cov);
}

lslam_status_t lslam_particle_pose(const lslam_filter_t *f, uint16_t particle, lslam_pose_t *out)
{
    if (f == NULL || out == NULL || f->initialised == 0u || particle >= f->prm.n_particles) {
        return LSLAM_ERR_ARG;
    }
    float pose[3];
    float cov[3];
    particle_now(f, &f->particle[particle], pose, cov);
    out->x_m = pose[0];
    out->y_m = pose[1];
    out->phi_rad = pose[2];
    return LSLAM_OK;
}

float lslam_log_weight(const lslam_filter_t *f, uint16_t particle)
{
    if (f == NULL || f->initialised == 0u || particle >= f->prm.n_particles) {
        return -INFINITY;
    }
    return f->pf.logw[particle];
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
    float pose[3];
    particle_now(f, &f->particle[particle], pose, cov);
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
        float pose[3];
        float pc[3];
        particle_now(f, &f->particle[i], pose, pc);
        const float w = expf(f->pf.logw[i] - lmax);
        sw += w;
        mx += w * pose[0];
        my += w * pose[1];
        sc += w * cosf(pose[2]);
        ss += w * sinf(pose[2]);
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
            const float w = expf(f->pf.logw[i] - lmax) / sw;
            float pose[3];
            float pc[3];
            particle_now(f, &f->particle[i], pose, pc);
            const float dx = pose[0] - mx;
            const float dy = pose[1] - my;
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
        out->P[0] = LSLAM_DKF(pt->P, st, a, a);
        out->P[1] = LSLAM_DKF(pt->P, st, a, a + 1u);
        out->P[2] = LSLAM_DKF(pt->P, st, a + 1u, a + 1u);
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
