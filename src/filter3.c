/* The 6-DoF filter (include/lslam/filter3.h; docs/algorithm.md section 10): its parameters, the
 * calls, the particle set's step (pf.c) and the accessors; the only file that knows every filter
 * kind, through the variant table (internal3.h): L-SLAM bounded and exact (dense3.c), FastSLAM
 * 1.0 and 2.0 (fastslam3.c). */
#include "lslam/filter3.h"

#include <math.h>
#include <string.h>

#include "check.h"
#include "clock.h"
#include "internal3.h"
#include "spread.h"
#include "lslam/model3.h"

/* the table, by lslam_filter_kind_t (lslam-paper is planar only) */
static const lslam3_variant_t *const k_variants[LSLAM_FILTER_COUNT] = {
    &lslam3_variant_lslam, &lslam3_variant_lslam_exact, NULL, &lslam3_variant_fastslam1, &lslam3_variant_fastslam2};

void lslam3_params_default(lslam3_params_t *prm)
{
    if (prm == NULL) {
        return;
    }
    memset(prm, 0, sizeof(*prm));
    const float deg = 0.017453293f;
    prm->n_particles = 20;
    prm->motion = LSLAM3_MOTION_AIRPLANE;
    prm->sigma_v_mps[0] = prm->sigma_v_mps[1] = prm->sigma_v_mps[2] = 0.05f;
    prm->sigma_w_rps[0] = prm->sigma_w_rps[1] = prm->sigma_w_rps[2] = 1.0f * deg;
    prm->sigma_range_m = 0.1f;
    prm->sigma_az_rad = 3.0f * deg;
    prm->sigma_el_rad = 3.0f * deg;
    prm->known_association = 0u;
    prm->gate_chi2 = 14.16f; /* 99.73 % of chi2 with 3 dof */
    prm->new_chi2 = 14.16f;
    prm->resample_ess_frac = 0.75f;
    prm->max_speed_mps = 50.0f;
    prm->max_rate_rps = 10.0f;
    prm->max_obs_range_m = 1000.0f;
    prm->min_obs_range_m = 0.01f;
    prm->min_point_sigma_m = 1e-4f;
    prm->max_gap_ms = 1000u;
    prm->kind = LSLAM_FILTER_LSLAM;
    prm->active_slots = LSLAM3_MAX_ACTIVE < 30 ? LSLAM3_MAX_ACTIVE : 30;
    prm->active_window = 0u;
    prm->ci_w_min = 0.05f;
    prm->ci_w_max = 0.95f;
    prm->ci_split = 1u;
    prm->rotation_proposal = 1u;
    prm->sampled_association = 1u;
    prm->retire_misses = 0u;
    prm->retire_chi2 = 30.0f;
    prm->band_new_scans = 0u;
    prm->band_new_sep_m = 0.5f;
    prm->promote_hits = 1u;
    prm->promote_scans = 40u;
    prm->delete_misses = 0u;
    prm->view_range_m = 0.0f;
    prm->view_az_rad = 2.0f * LSLAM_PI;
    prm->view_el_rad = LSLAM_PI;
    prm->view_yaw_rad = 0.0f;
    prm->view_pitch_rad = 0.0f;
    prm->view_margin_m = 0.3f;
    prm->p_detect = 0.0f;
    prm->p_redetect = 0.0f;
    prm->revisit_min = 0u;
    prm->revisit_radius_m = 5.0f;
    prm->revisit_tol_m = 0.4f;
    prm->revisit_old_scans = 80u;
    prm->revisit_young_scans = 150u;
    prm->revisit_drift = 0.05f;
}

/* R (row-major) re-orthonormalised into out when it is a rotation up to rounding: every entry of
 * R^T R - I within 0.05 and det R > 0 (a matrix that is no rotation is refused, not repaired) */
static int as_rotation(const float R[9], float out[9])
{
    for (int i = 0; i < 9; i++) {
        if (!isfinite(R[i])) {
            return 0;
        }
    }
    for (int a = 0; a < 3; a++) {
        for (int b = 0; b < 3; b++) {
            const float d = R[a] * R[b] + R[3 + a] * R[3 + b] + R[6 + a] * R[6 + b] - (a == b ? 1.0f : 0.0f);
            if (!(fabsf(d) <= 0.05f)) {
                return 0;
            }
        }
    }
    const float det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
                      R[2] * (R[3] * R[7] - R[4] * R[6]);
    if (!(det > 0.0f)) {
        return 0;
    }
    memcpy(out, R, 9 * sizeof(float));
    lslam_r3_orthonormalise(out);
    return 1;
}

/* the largest value a float parameter may take here (a finite bound below FLT_MAX) */
#define BIG 3.0e38f
#define NEED(field, v, lo, hi, lo_open, hi_open) LSLAM_NEED(e, field, v, lo, hi, lo_open, hi_open)

lslam_status_t lslam3_params_check(const lslam3_params_t *p, lslam_param_error_t *e)
{
    static const char *const sv[3] = {"sigma_v_mps[0]", "sigma_v_mps[1]", "sigma_v_mps[2]"};
    static const char *const sw[3] = {"sigma_w_rps[0]", "sigma_w_rps[1]", "sigma_w_rps[2]"};
    if (lslam_check_start(p, e) != LSLAM_OK) {
        return LSLAM_ERR_ARG;
    }
    LSLAM_NEED_KIND(e, p->kind, k_variants[p->kind] != NULL, "lslam-paper is a planar filter only");
    NEED("n_particles", p->n_particles, 1.0f, (float)LSLAM_MAX_PARTICLES, 0, 0);
    NEED("motion", p->motion, 0.0f, (float)LSLAM3_MOTION_RIGID, 0, 0);
    for (int i = 0; i < 3; i++) {
        NEED(sv[i], p->sigma_v_mps[i], 0.0f, BIG, 0, 0);
        NEED(sw[i], p->sigma_w_rps[i], 0.0f, BIG, 0, 0);
    }
    NEED("sigma_range_m", p->sigma_range_m, 0.0f, BIG, 1, 0);
    NEED("sigma_az_rad", p->sigma_az_rad, 0.0f, BIG, 1, 0);
    NEED("sigma_el_rad", p->sigma_el_rad, 0.0f, BIG, 1, 0);
    NEED("known_association", p->known_association, 0.0f, 1.0f, 0, 0);
    NEED("gate_chi2", p->gate_chi2, 0.0f, BIG, 1, 0);
    NEED("new_chi2", p->new_chi2, p->gate_chi2, BIG, 0, 0);
    NEED("resample_ess_frac", p->resample_ess_frac, 0.0f, 1.0f, 0, 0);
    NEED("max_speed_mps", p->max_speed_mps, 0.0f, BIG, 1, 0);
    NEED("max_rate_rps", p->max_rate_rps, 0.0f, BIG, 1, 0);
    NEED("max_obs_range_m", p->max_obs_range_m, 0.0f, BIG, 1, 0);
    NEED("min_obs_range_m", p->min_obs_range_m, 0.0f, p->max_obs_range_m, 0, 0);
    NEED("min_point_sigma_m", p->min_point_sigma_m, 0.0f, 1.0e18f, 0, 0);
    NEED("max_gap_ms", p->max_gap_ms, 1.0f, 3600000.0f, 0, 0);
    NEED("max_updates", p->max_updates, 0.0f, (float)LSLAM3_MAX_OBS, 0, 0);
    NEED("active_slots", p->active_slots, 1.0f, (float)LSLAM3_MAX_ACTIVE, 0, 0);
    NEED("ci_w_max", p->ci_w_max, -BIG, 1.0f, 0, 1);
    NEED("ci_w_min", p->ci_w_min, 0.0f, p->ci_w_max, 1, 0);
    NEED("ci_split", p->ci_split, 0.0f, 1.0f, 0, 0);
    NEED("rotation_proposal", p->rotation_proposal, 0.0f, 1.0f, 0, 0);
    NEED("sampled_association", p->sampled_association, 0.0f, 1.0f, 0, 0);
    NEED("joint_compat", p->joint_compat, 0.0f, 2.0f, 0, 0);
    NEED("retire_chi2", p->retire_chi2, 0.0f, BIG, 1, 0);
    NEED("band_new_sep_m", p->band_new_sep_m, 0.0f, BIG, 0, 0);
    NEED("promote_hits", p->promote_hits, 1.0f, 255.0f, 0, 0);
    NEED("view_range_m", p->view_range_m, 0.0f, BIG, 0, 0);
    NEED("p_detect", p->p_detect, 0.0f, 1.0f, 0, 1);
    NEED("p_redetect", p->p_redetect, 0.0f, 1.0f, 0, 1);
    if ((p->delete_misses != 0u || p->p_detect > 0.0f) && !(p->view_range_m > 0.0f)) { /* the evidence needs the view */
        return lslam_refuse(e, "view_range_m", p->view_range_m, 0.0f, BIG, 1, 0,
                            "delete_misses and p_detect need the sensor's view: its range (view_range_m) and angles");
    }
    NEED("view_az_rad", p->view_az_rad, 0.0f, 2.0f * LSLAM_PI, 1, 0);
    NEED("view_el_rad", p->view_el_rad, 0.0f, LSLAM_PI, 1, 0);
    NEED("view_yaw_rad", p->view_yaw_rad, -LSLAM_PI, LSLAM_PI, 0, 0);
    NEED("view_pitch_rad", p->view_pitch_rad, -0.5f * LSLAM_PI, 0.5f * LSLAM_PI, 0, 0);
    NEED("view_margin_m", p->view_margin_m, 0.0f, BIG, 0, 0);
    NEED("revisit_radius_m", p->revisit_radius_m, 0.0f, BIG, 1, 0);
    NEED("revisit_tol_m", p->revisit_tol_m, 0.0f, BIG, 1, 0);
    NEED("revisit_old_scans", p->revisit_old_scans, 1.0f, 65535.0f, 0, 0);
    NEED("revisit_young_scans", p->revisit_young_scans, 1.0f, (float)(LSLAM3_REVISIT_RING - 1), 0, 0);
    NEED("revisit_drift", p->revisit_drift, 0.0f, BIG, 0, 0);
    return LSLAM_OK;
}

#undef NEED

const lslam3_variant_t *lslam3_variant_of(lslam_filter_kind_t kind)
{
    return k_variants[kind];
}

lslam_status_t lslam3_init_build(lslam3_filter_t *f, const lslam3_params_t *prm, const float p0[3], const float R0[9],
                                 uint64_t seed, uint32_t build_key, size_t filter_bytes)
{
    if (build_key != LSLAM_BUILD_KEY || filter_bytes != sizeof(lslam3_filter_t)) {
        return LSLAM_ERR_BUILD;
    }
    if (f == NULL || prm == NULL || p0 == NULL || R0 == NULL) {
        return LSLAM_ERR_ARG;
    }
    float Rs[9];
    if (!isfinite(p0[0]) || !isfinite(p0[1]) || !isfinite(p0[2]) || !as_rotation(R0, Rs)) {
        return LSLAM_ERR_NUMERIC;
    }
    if (lslam3_params_check(prm, NULL) != LSLAM_OK) {
        return LSLAM_ERR_CONFIG;
    }
    f->prm = *prm;
    f->variant = k_variants[prm->kind];
    lslam_rng_seed(&f->rng, seed);
    f->t_us = INT64_MIN;
    memset(f->u, 0, sizeof(f->u));
    f->have_control = 0u;
    f->scan = 0u;
    f->next_id = 1u;
    f->odo_m = 0.0f;
    memset(f->rv_id, 0, sizeof(f->rv_id));
    memset(f->rv_odo, 0, sizeof(f->rv_odo));
    memset(&f->cnt, 0, sizeof(f->cnt));
    f->n_last_obs = 0u;
    memset(f->obs_lm, 0, sizeof(f->obs_lm));
    for (uint16_t i = 0; i < prm->n_particles; i++) {
        lslam3_particle_t *pt = &f->particle[i];
        memcpy(pt->R, Rs, sizeof(pt->R));
        pt->n_lm = 0u;
        pt->n_active = 0u;
        memset(pt->Seta, 0, sizeof(pt->Seta));
        memset(pt->Cpe, 0, sizeof(pt->Cpe));
        for (int c = 0; c < 3; c++) {
            pt->x[c] = p0[c];
        }
        /* the position's block (packed); FastSLAM 2.0's whole pose Gaussian (6 x 6) */
        const size_t nz = lslam_dkf_rows_size(DIM3, 3u);
        memset(pt->P, 0, (nz > 36u ? nz : 36u) * sizeof(float));
    }
    lslam_pf_reset(&f->pf, prm->n_particles);
    f->initialised = 1u;
    return LSLAM_OK;
}

lslam_status_t lslam3_spread(lslam3_filter_t *f, const float lo[4], const float hi[4])
{
    if (f == NULL || lo == NULL || hi == NULL) {
        return LSLAM_ERR_ARG;
    }
    if (f->initialised == 0u || f->scan != 0u) {
        return LSLAM_ERR_STATE;
    }
    if (!lslam_spread_bounds_ok(lo, hi, 4)) {
        return LSLAM_ERR_NUMERIC;
    }
    const float c2 = lslam_spread_cell(f->prm.n_particles, 4) * lslam_spread_cell(f->prm.n_particles, 4);
    for (uint16_t i = 0; i < f->prm.n_particles; i++) {
        lslam3_particle_t *pt = &f->particle[i];
        for (int c = 0; c < 3; c++) {
            pt->x[c] = lslam_spread_draw(&f->rng, lo[c], hi[c]);
        }
        if (f->variant->pos_cov_set != NULL) {
            /* the position a Gaussian given the rotation (L-SLAM's linear part, FastSLAM 2.0's
             * pose): each particle's covers its cell of (x, y, z, heading), as lslam_spread's */
            const float P[6] = {c2 * lslam_spread_var(lo[0], hi[0]), 0.0f, 0.0f, c2 * lslam_spread_var(lo[1], hi[1]),
                                0.0f, c2 * lslam_spread_var(lo[2], hi[2])};
            f->variant->pos_cov_set(pt, P);
        }
        /* the start's rotation turned about the world's vertical: its pitch and roll kept */
        const float a = lslam_spread_turn(&f->rng, lo[3], hi[3]);
        const float c = cosf(a), s = sinf(a);
        const float Rz[9] = {c, -s, 0.0f, s, c, 0.0f, 0.0f, 0.0f, 1.0f};
        float R[9];
        mat3_mul(Rz, pt->R, R);
        lslam_r3_orthonormalise(R);
        memcpy(pt->R, R, sizeof(R));
    }
    return LSLAM_OK;
}

/* refuse a time before the filter's; else integrate the held control up to it */
static lslam_status_t advance(lslam3_filter_t *f, int64_t t_us)
{
    if (t_us < f->t_us) {
        f->cnt.rejected_inputs++;
        return LSLAM_ERR_TIME;
    }
    if (f->have_control != 0u && t_us > f->t_us) {
        const float dt = lslam_interval_s(f->t_us, t_us, f->prm.max_gap_ms, &f->cnt.time_gaps);
        for (uint16_t i = 0; i < f->prm.n_particles; i++) {
            f->variant->motion(f, &f->particle[i], dt);
        }
        float vb[3], sv[3], wm[3];
        lslam3_controls(f, vb, sv, wm);
        f->odo_m += sqrtf(vb[0] * vb[0] + vb[1] * vb[1] + vb[2] * vb[2]) * dt;
    }
    f->t_us = t_us;
    return LSLAM_OK;
}

static lslam_status_t control(lslam3_filter_t *f, int64_t t_us, const float u[6], const float *R_given)
{
    if (f == NULL || u == NULL) {
        return LSLAM_ERR_ARG;
    }
    if (f->initialised == 0u) {
        return LSLAM_ERR_STATE;
    }
    const int nu = f->prm.motion == LSLAM3_MOTION_AIRPLANE ? 3 : 6;
    int finite = 1;
    for (int i = 0; i < nu; i++) {
        finite = finite && isfinite(u[i]);
    }
    float Rg[9];
    if (!finite || (R_given != NULL && !as_rotation(R_given, Rg))) {
        f->cnt.rejected_inputs++;
        return LSLAM_ERR_NUMERIC;
    }
    const float vmax = f->prm.max_speed_mps;
    const float wmax = f->prm.max_rate_rps;
    int within = 1;
    for (int i = 0; i < nu; i++) {
        const int is_rate = f->prm.motion == LSLAM3_MOTION_AIRPLANE ? i > 0 : i >= 3;
        within = within && fabsf(u[i]) <= (is_rate ? wmax : vmax);
    }
    if (!within) {
        f->cnt.rejected_inputs++;
        return LSLAM_ERR_LIMIT;
    }
    const lslam_status_t st = advance(f, t_us);
    if (st != LSLAM_OK) {
        return st;
    }
    if (R_given != NULL) {
        for (uint16_t i = 0; i < f->prm.n_particles; i++) {
            lslam3_particle_t *pt = &f->particle[i];
            memcpy(pt->R, Rg, sizeof(Rg));
            memset(pt->Seta, 0, sizeof(pt->Seta)); /* the rotation known: no deviation */
            memset(pt->Cpe, 0, sizeof(pt->Cpe));
            if (f->variant->rotation_given != NULL) {
                f->variant->rotation_given(pt);
            }
        }
    }
    memcpy(f->u, u, (size_t)nu * sizeof(float));
    f->have_control = 1u;
    f->cnt.controls++;
    return LSLAM_OK;
}

lslam_status_t lslam3_control(lslam3_filter_t *f, int64_t t_us, const float u[6])
{
    return control(f, t_us, u, NULL);
}

lslam_status_t lslam3_control_aided(lslam3_filter_t *f, int64_t t_us, const float u[6], const float R_given[9])
{
    if (R_given == NULL) {
        return LSLAM_ERR_ARG;
    }
    return control(f, t_us, u, R_given);
}

/* the particle set's step (lslam_pf_step) over one scan */
typedef struct {
    lslam3_filter_t *f;
    uint16_t n;
} step_ctx_t;

/* resampling's copy (internal3.h) */
void lslam3_particle_copy(lslam3_filter_t *f, uint16_t dst, uint16_t src)
{
    lslam3_particle_t *d = &f->particle[dst];
    const lslam3_particle_t *s = &f->particle[src];
    size_t nx;
    size_t nP;
    f->variant->copy_size(s, &nx, &nP);
    memcpy(d->R, s->R, sizeof(d->R));
    memcpy(d->x, s->x, nx * sizeof(float));
    memcpy(d->P, s->P, nP * sizeof(float));
    memcpy(d->slot_lm, s->slot_lm, (size_t)s->n_active * sizeof(uint16_t));
    memcpy(d->lm, s->lm, (size_t)s->n_lm * sizeof(lslam3_landmark_t));
    memcpy(d->Seta, s->Seta, sizeof(d->Seta));
    memcpy(d->Cpe, s->Cpe, sizeof(d->Cpe));
    d->n_active = s->n_active;
    d->n_lm = s->n_lm;
    memcpy(f->obs_lm[dst], f->obs_lm[src], (size_t)f->n_last_obs * sizeof(f->obs_lm[0][0]));
}

static void copy_particle(void *ctx, uint16_t dst, uint16_t src)
{
    lslam3_particle_copy(((const step_ctx_t *)ctx)->f, dst, src);
}

/* the check after a particle's scan (every exit of it, a fault's too): the rotation and the
 * proposal's deviation finite, the variant's state and every landmark record outside the dense
 * filter checked (negative variances set to 0, counted in psd_repairs); -1 when a value is not
 * finite (the particle faults). O(n + L) */
static int check_particle(lslam3_filter_t *f, lslam3_particle_t *pt)
{
    int ok = 1;
    for (int q = 0; q < 9; q++) {
        ok = ok && isfinite(pt->R[q]) && isfinite(pt->Cpe[q]) && (q >= 6 || isfinite(pt->Seta[q]));
    }
    ok = f->variant->check(f, pt) == 0 && ok;
    ok = lslam3_check_records(f, pt) == 0 && ok;
    return ok ? 0 : -1;
}

static void step_observe(void *ctx, uint16_t i, float *logw, int live)
{
    const step_ctx_t *c = ctx;
    /* n was checked against LSLAM3_MAX_OBS by the call; the bound again for the compiler */
    const uint16_t n = c->n <= LSLAM3_MAX_OBS ? c->n : (uint16_t)LSLAM3_MAX_OBS;
    lslam3_filter_t *f = c->f;
    _Static_assert(LSLAM_ID_UNKNOWN == 0xFFFFFFFFu, "the record cleared bytewise");
    memset(f->obs_lm[i], 0xFF, (size_t)n * sizeof(f->obs_lm[i][0])); /* every one LSLAM_ID_UNKNOWN */
    if (!live) {
        return; /* a faulted particle waits for resampling */
    }
    f->variant->observe(f, &f->particle[i], logw, n);
    if (check_particle(f, &f->particle[i]) != 0 && isfinite(*logw)) {
        lslam_pf_fault(logw, &f->cnt.numeric_faults);
    }
    /* its record of what each observation became (lslam3_obs_landmark) */
    for (uint16_t k = 0; k < n; k++) {
        const uint8_t d = f->as.decision[k];
        if (d == LSLAM_DEC_MATCH || d == LSLAM_DEC_NEW) {
            f->obs_lm[i][k] = f->as.lmid[k];
        }
    }
}

/* the scan in f->pts (checked): motion up to t_us, then the particle set's step; rep (may be NULL)
 * what the step did, as the planar filter's */
static lslam_status_t observe_points(lslam3_filter_t *f, int64_t t_us, uint16_t n, lslam_step_report_t *rep)
{
    const lslam3_counters_t c0 = f->cnt;
    const lslam_status_t st = advance(f, t_us);
    if (st != LSLAM_OK) {
        return st;
    }
    f->scan++;
    f->n_last_obs = n;
    f->rv_id[f->scan % LSLAM3_REVISIT_RING] = f->next_id; /* the revisit's history (revisit3.c) */
    f->rv_odo[f->scan % LSLAM3_REVISIT_RING] = f->odo_m;
    step_ctx_t ctx = {f, n};
    int all_faulted;
    float ess;
    const uint8_t resampled = (uint8_t)lslam_pf_step(&f->pf, &f->rng, step_observe, copy_particle, &ctx,
                                                     f->prm.resample_ess_frac, &f->cnt.numeric_faults, &all_faulted,
                                                     &ess);
    if (all_faulted) {
        f->cnt.weight_resets++;
    }
    if (resampled) {
        f->cnt.resamples++;
    }
    f->cnt.scans++;
    if (rep != NULL) {
        LSLAM_STEP_REPORT(rep, &f->cnt, &c0, n, resampled, ess, 0u);
    }
    return LSLAM_OK;
}

/* the common checks of a scan call (pf.h, the planar filter's); LSLAM_OK to go on */
static lslam_status_t scan_args(lslam3_filter_t *f, const void *obs, uint16_t n)
{
    if (f == NULL) {
        return LSLAM_ERR_ARG;
    }
    return lslam_pf_scan_args(f->initialised, obs, n, LSLAM3_MAX_OBS, &f->cnt.rejected_inputs);
}

static lslam_status_t refuse(lslam3_filter_t *f, lslam_status_t st)
{
    f->cnt.rejected_inputs++;
    return st;
}

lslam_status_t lslam3_observe(lslam3_filter_t *f, int64_t t_us, const lslam3_obs_t *obs, uint16_t n,
                              lslam_step_report_t *rep)
{
    const lslam_status_t st = scan_args(f, obs, n);
    if (st != LSLAM_OK) {
        return st;
    }
    const lslam3_params_t *prm = &f->prm;
    /* the angles' domains: an azimuth in (-pi, pi] or [0, 2 pi), an elevation in [-pi/2, pi/2],
     * each with 5 sigma of its noise (a sensor that adds noise without wrapping) */
    const float max_az = 2.0f * LSLAM_PI + 5.0f * prm->sigma_az_rad;
    const float max_el = 0.5f * LSLAM_PI + 5.0f * prm->sigma_el_rad + 1e-4f;
    for (uint16_t k = 0; k < n; k++) {
        if (!isfinite(obs[k].range_m) || !(fabsf(obs[k].az_rad) <= max_az) || !(fabsf(obs[k].el_rad) <= max_el) ||
            !(obs[k].range_m > 0.0f)) {
            return refuse(f, LSLAM_ERR_NUMERIC);
        }
        if (obs[k].range_m > prm->max_obs_range_m) {
            return refuse(f, LSLAM_ERR_LIMIT);
        }
        if (obs[k].range_m < prm->min_obs_range_m) {
            return refuse(f, LSLAM_ERR_LIMIT);
        }
    }
    if (t_us < f->t_us) {
        return refuse(f, LSLAM_ERR_TIME);
    }
    /* eq. 5 and its first-order covariance: the body-frame point */
    for (uint16_t k = 0; k < n; k++) {
        lslam3_point_t *q = &f->pts[k];
        lslam_sph_to_body(obs[k].range_m, obs[k].az_rad, obs[k].el_rad, prm->sigma_range_m, prm->sigma_az_rad,
                          prm->sigma_el_rad, q->z, q->Q);
        q->id = obs[k].id;
        f->sph[k] = obs[k];
    }
    f->scan_sph = 1u;
    return observe_points(f, t_us, n, rep);
}

lslam_status_t lslam3_observe_points(lslam3_filter_t *f, int64_t t_us, const lslam3_point_t *pts, uint16_t n,
                                     lslam_step_report_t *rep)
{
    const lslam_status_t st = scan_args(f, pts, n);
    if (st != LSLAM_OK) {
        return st;
    }
    for (uint16_t k = 0; k < n; k++) {
        const lslam3_point_t *q = &pts[k];
        int finite = 1;
        for (int i = 0; i < 6; i++) {
            finite = finite && isfinite(q->Q[i]) && (i >= 3 || isfinite(q->z[i]));
        }
        float Qi[6];
        /* positive definite: the leading minors (Sylvester) */
        if (!finite || !(q->Q[0] > 0.0f) || !(q->Q[0] * q->Q[3] - q->Q[1] * q->Q[1] > 0.0f) ||
            !(sym3_inv(q->Q, Qi) > 0.0f)) {
            return refuse(f, LSLAM_ERR_NUMERIC);
        }
        /* beyond reach; located better than min_point_sigma_m in some direction; or no better
         * than max_obs_range_m along an axis (no information, and a landmark started with such a
         * variance loses the next update's to float cancellation) */
        const float r2 = f->prm.max_obs_range_m * f->prm.max_obs_range_m;
        if (!(q->z[0] * q->z[0] + q->z[1] * q->z[1] + q->z[2] * q->z[2] <= r2) ||
            !sym3_eig_at_least(q->Q, f->prm.min_point_sigma_m * f->prm.min_point_sigma_m) ||
            !(q->Q[0] <= r2 && q->Q[3] <= r2 && q->Q[5] <= r2)) {
            return refuse(f, LSLAM_ERR_LIMIT);
        }
        if (q->z[0] * q->z[0] + q->z[1] * q->z[1] + q->z[2] * q->z[2] <
            f->prm.min_obs_range_m * f->prm.min_obs_range_m) {
            return refuse(f, LSLAM_ERR_LIMIT);
        }
    }
    if (t_us < f->t_us) {
        return refuse(f, LSLAM_ERR_TIME);
    }
    if (n > 0u) { /* pts may be NULL for an empty scan (memcpy's source never may) */
        memcpy(f->pts, pts, (size_t)n * sizeof(*pts));
    }
    f->scan_sph = 0u;
    return observe_points(f, t_us, n, rep);
}

/* the rotation nearest M (Frobenius): the orthogonal polar factor, by Newton's iteration
 * X <- (X + X^-T) / 2 (quadratic near a rotation); M with det <= 0 (rotations spread over more
 * than a half turn) has no nearest rotation of det +1 to converge to: the fallback is used */
static void chordal(float M[9], const float fallback[9])
{
    for (int it = 0; it < 8; it++) {
        const float *X = M;
        const float c[9] = {X[4] * X[8] - X[5] * X[7], X[5] * X[6] - X[3] * X[8], X[3] * X[7] - X[4] * X[6],
                            X[2] * X[7] - X[1] * X[8], X[0] * X[8] - X[2] * X[6], X[1] * X[6] - X[0] * X[7],
                            X[1] * X[5] - X[2] * X[4], X[2] * X[3] - X[0] * X[5], X[0] * X[4] - X[1] * X[3]};
        const float det = X[0] * c[0] + X[1] * c[1] + X[2] * c[2];
        if (!(det > 1e-6f)) {
            memcpy(M, fallback, 9 * sizeof(float));
            return;
        }
        /* X^-T = cofactor(X) / det */
        for (int i = 0; i < 9; i++) {
            M[i] = 0.5f * (M[i] + c[i] / det);
        }
    }
    lslam_r3_orthonormalise(M);
}

lslam_status_t lslam3_estimate(const lslam3_filter_t *f, float p[3], float R[9])
{
    if (f == NULL) {
        return LSLAM_ERR_ARG;
    }
    if (f->initialised == 0u) {
        return LSLAM_ERR_STATE;
    }
    float ws = 0.0f;
    float pm[3] = {0.0f, 0.0f, 0.0f};
    float Rm[9] = {0.0f};
    for (uint16_t i = 0; i < f->prm.n_particles; i++) {
        const float lw = f->pf.logw[i];
        const float w = isfinite(lw) ? expf(lw) : 0.0f; /* relative: the heaviest is 1 */
        ws += w;
        for (int c = 0; c < 3; c++) {
            pm[c] += w * f->particle[i].x[c];
        }
        for (int c = 0; c < 9; c++) {
            Rm[c] += w * f->particle[i].R[c];
        }
    }
    if (!(ws > 0.0f)) {
        ws = 1.0f;
    }
    if (p != NULL) {
        for (int c = 0; c < 3; c++) {
            p[c] = pm[c] / ws;
        }
    }
    if (R != NULL) {
        for (int c = 0; c < 9; c++) {
            R[c] = Rm[c] / ws;
        }
        chordal(R, f->particle[lslam_pf_best(&f->pf)].R);
    }
    return LSLAM_OK;
}

lslam_status_t lslam3_position_cov(const lslam3_filter_t *f, float P[6])
{
    if (f == NULL || P == NULL) {
        return LSLAM_ERR_ARG;
    }
    if (f->initialised == 0u) {
        return LSLAM_ERR_STATE;
    }
    float pm[3];
    (void)lslam3_estimate(f, pm, NULL);
    float ws = 0.0f;
    float S[6] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    for (uint16_t i = 0; i < f->prm.n_particles; i++) {
        const float lw = f->pf.logw[i];
        const float w = isfinite(lw) ? expf(lw) : 0.0f;
        if (!(w > 0.0f)) {
            continue;
        }
        const lslam3_particle_t *pt = &f->particle[i];
        float Pi[6];
        f->variant->pos_cov(f, pt, Pi);
        const float d[3] = {pt->x[0] - pm[0], pt->x[1] - pm[1], pt->x[2] - pm[2]};
        uint16_t q = 0;
        for (int r = 0; r < 3; r++) {
            for (int c = r; c < 3; c++, q++) {
                S[q] += w * (Pi[q] + d[r] * d[c]);
            }
        }
        ws += w;
    }
    if (!(ws > 0.0f)) {
        return LSLAM_ERR_NUMERIC;
    }
    for (int q = 0; q < 6; q++) {
        P[q] = S[q] / ws;
    }
    return LSLAM_OK;
}

static int valid(const lslam3_filter_t *f, uint16_t particle)
{
    return f != NULL && f->initialised != 0u && particle < f->prm.n_particles;
}

uint16_t lslam3_landmark_count(const lslam3_filter_t *f, uint16_t particle)
{
    return valid(f, particle) ? f->particle[particle].n_lm : 0u;
}

uint16_t lslam3_active_count(const lslam3_filter_t *f, uint16_t particle)
{
    return valid(f, particle) ? f->particle[particle].n_active : 0u;
}

lslam_status_t lslam3_landmark_get(const lslam3_filter_t *f, uint16_t particle, uint16_t i, float m[3], float P[6],
                               uint32_t *id)
{
    if (!valid(f, particle) || i >= f->particle[particle].n_lm) {
        return LSLAM_ERR_ARG;
    }
    const lslam3_particle_t *pt = &f->particle[particle];
    const lslam3_landmark_t *lm = &pt->lm[i];
    if (lm->slot != LSLAM_NONE) {
        const uint16_t a = lslam3_slot_index(lm->slot);
        if (m != NULL) {
            memcpy(m, &pt->x[a], 3 * sizeof(float));
        }
        if (P != NULL) {
            lslam3_block(pt->P, a, P);
        }
    } else {
        if (m != NULL) {
            memcpy(m, lm->m, sizeof(lm->m));
        }
        if (P != NULL) {
            memcpy(P, lm->P, sizeof(lm->P));
        }
    }
    if (id != NULL) {
        *id = lm->id;
    }
    return LSLAM_OK;
}

lslam_status_t lslam3_particle_pose(const lslam3_filter_t *f, uint16_t particle, float p[3], float P[6], float R[9])
{
    if (!valid(f, particle)) {
        return LSLAM_ERR_ARG;
    }
    const lslam3_particle_t *pt = &f->particle[particle];
    if (p != NULL) {
        memcpy(p, pt->x, 3 * sizeof(float));
    }
    if (P != NULL) {
        f->variant->pos_cov(f, pt, P);
    }
    if (R != NULL) {
        memcpy(R, pt->R, sizeof(pt->R));
    }
    return LSLAM_OK;
}

float lslam3_log_weight(const lslam3_filter_t *f, uint16_t particle)
{
    return valid(f, particle) ? f->pf.logw[particle] : -INFINITY;
}

uint16_t lslam3_particle_parent(const lslam3_filter_t *f, uint16_t particle)
{
    return valid(f, particle) ? f->pf.parent[particle] : LSLAM_NONE;
}

uint16_t lslam3_best_particle(const lslam3_filter_t *f)
{
    if (f == NULL || f->initialised == 0u) {
        return 0;
    }
    return lslam_pf_best(&f->pf);
}

uint32_t lslam3_obs_landmark(const lslam3_filter_t *f, uint16_t particle, uint16_t k)
{
    if (!valid(f, particle) || k >= f->n_last_obs) {
        return LSLAM_ID_UNKNOWN;
    }
    return f->obs_lm[particle][k];
}

const lslam3_counters_t *lslam3_counters(const lslam3_filter_t *f)
{
    return f != NULL ? &f->cnt : NULL;
}
