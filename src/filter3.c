/* 6-DoF L-SLAM, the exact and the bounded variant (include/lslam/filter3.h; docs/algorithm.md
 * section 10). Per particle: the sampled rotation R, one dense linear Kalman filter over
 * [p, theta of each active slot] (densekf.h with D = 3, the planar filter's code) and the
 * landmark table (frozen ones keep their marginal there). The particle machinery is pf.c's, the
 * association's bookkeeping assoc.c's, the models model3.c's. */
#include "lslam/filter3.h"

#include <math.h>
#include <string.h>

#include "assoc_core.h"
#include "clock.h"
#include "densekf.h"
#include "ekf.h"
#include "lslam/model3.h"
#include "mat.h"
#include "pf.h"

#define DIM3 LSLAM3_DENSE_DIM
_Static_assert(LSLAM_DKF_PACKED(LSLAM3_DENSE_DIM) >= 36, "FastSLAM 2.0's 6 x 6 pose Gaussian lives in the dense array");

static uint16_t dim(const lslam3_particle_t *pt)
{
    return (uint16_t)(3u + 3u * pt->n_active);
}

static uint16_t slot_index(uint16_t u)
{
    return (uint16_t)(3u + 3u * u);
}

/* the packed 3x3 block at (a, a) */
static void block(const float *P, uint16_t a, float out[6])
{
    for (int c = 0; c < 3; c++) {
        for (int d = c; d < 3; d++) {
            out[lslam_sym_index(3, c, d)] = LSLAM_DKF(P, DIM3, a + c, a + d);
        }
    }
}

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
    prm->variant = LSLAM3_BOUNDED;
    prm->active_slots = LSLAM3_MAX_ACTIVE < 30 ? LSLAM3_MAX_ACTIVE : 30;
    prm->active_window = 0u;
    prm->ci_w_min = 0.05f;
    prm->ci_w_max = 0.95f;
    prm->ci_split = 1u;
    prm->rotation_proposal = 1u;
    prm->sampled_association = 1u;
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

static int in(float v, float lo, float hi)
{
    return v >= lo && v <= hi;
}

static lslam_status_t check(const lslam3_params_t *p)
{
    const float big = 3.0e38f;
    int ok = p->n_particles >= 1u && p->n_particles <= LSLAM_MAX_PARTICLES && p->motion <= LSLAM3_MOTION_RIGID;
    for (int i = 0; i < 3; i++) {
        ok = ok && in(p->sigma_v_mps[i], 0.0f, big) && in(p->sigma_w_rps[i], 0.0f, big);
    }
    ok = ok && p->sigma_range_m > 0.0f && p->sigma_az_rad > 0.0f && p->sigma_el_rad > 0.0f &&
         in(p->sigma_range_m, 0.0f, big) && in(p->sigma_az_rad, 0.0f, big) && in(p->sigma_el_rad, 0.0f, big) &&
         p->known_association <= 1u && p->gate_chi2 > 0.0f && in(p->gate_chi2, 0.0f, big) &&
         in(p->new_chi2, p->gate_chi2, big) && in(p->resample_ess_frac, 0.0f, 1.0f) && p->max_speed_mps > 0.0f &&
         p->max_rate_rps > 0.0f && p->max_obs_range_m > 0.0f && in(p->max_speed_mps, 0.0f, big) &&
         in(p->max_rate_rps, 0.0f, big) && in(p->max_obs_range_m, 0.0f, big) && in(p->min_obs_range_m, 0.0f, p->max_obs_range_m) &&
         in(p->min_point_sigma_m, 0.0f, 1.0e18f) && p->max_gap_ms >= 1u &&
         p->max_gap_ms <= 3600000u && p->max_updates <= LSLAM3_MAX_OBS && p->variant <= LSLAM3_FASTSLAM2 &&
         p->active_slots >= 1u &&
         p->active_slots <= LSLAM3_MAX_ACTIVE && p->ci_w_min > 0.0f &&
         p->ci_w_min <= p->ci_w_max && p->ci_w_max < 1.0f && p->ci_split <= 1u && p->rotation_proposal <= 1u &&
         p->sampled_association <= 1u;
    return ok ? LSLAM_OK : LSLAM_ERR_CONFIG;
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
    if (check(prm) != LSLAM_OK) {
        return LSLAM_ERR_CONFIG;
    }
    f->prm = *prm;
    lslam_rng_seed(&f->rng, seed);
    f->t_us = INT64_MIN;
    memset(f->u, 0, sizeof(f->u));
    f->have_control = 0u;
    f->scan = 0u;
    f->next_id = 1u;
    memset(&f->cnt, 0, sizeof(f->cnt));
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

/* the held control as body velocity vb, its noise sv and the measured body rates wm */
static void controls(const lslam3_filter_t *f, float vb[3], float sv[3], float wm[3])
{
    const lslam3_params_t *prm = &f->prm;
    const float *u = f->u;
    if (prm->motion == LSLAM3_MOTION_AIRPLANE) {
        vb[0] = u[0];
        vb[1] = vb[2] = 0.0f;
        sv[0] = prm->sigma_v_mps[0];
        sv[1] = sv[2] = 0.0f;
        wm[0] = u[1];
        wm[1] = u[2];
        wm[2] = 0.0f;
    } else {
        for (int i = 0; i < 3; i++) {
            vb[i] = u[i];
            sv[i] = prm->sigma_v_mps[i];
            wm[i] = u[3 + i];
        }
    }
}

/* R turned by the body rates w over dt with the vehicle's model */
static void turn(const lslam3_filter_t *f, float R[9], const float w[3], float dt)
{
    float none[3] = {0.0f, 0.0f, 0.0f};
    const float zero[3] = {0.0f, 0.0f, 0.0f};
    if (f->prm.motion == LSLAM3_MOTION_AIRPLANE) {
        (void)lslam_airplane_step(none, R, 0.0f, w[0], w[1], dt);
    } else {
        (void)lslam_rigid_step(none, R, zero, w, dt);
    }
}

/* the translation over dt from rotation R: the midpoint rotation Rm (R turned by the measured
 * rates over dt / 2 with the same model: second order, where the start's rotation would bias
 * every turn), the mean dt Rm v with the measured velocity, and its covariance
 * Q = dt^2 Rm (Sv + [v]x A [v]x^T) Rm^T: the velocity noise Sv = diag(sv^2) (the airplane: the
 * speed's along e_x) and the midpoint rotation's error A = diag(sw^2) dt^2 / 4 (the rate noise over
 * dt / 2) turning the velocity */
static void translation(const lslam3_filter_t *f, const float R[9], float dt, float Rm[9], float dp[3], float Q[6])
{
    const lslam3_params_t *prm = &f->prm;
    float vb[3];
    float sv[3];
    float wm[3];
    controls(f, vb, sv, wm);
    memcpy(Rm, R, 9 * sizeof(float));
    turn(f, Rm, wm, 0.5f * dt);
    const float h2 = 0.25f * dt * dt;
    const float a0 = h2 * prm->sigma_w_rps[0] * prm->sigma_w_rps[0];
    const float a1 = h2 * prm->sigma_w_rps[1] * prm->sigma_w_rps[1];
    const float a2 = prm->motion == LSLAM3_MOTION_AIRPLANE ? 0.0f : h2 * prm->sigma_w_rps[2] * prm->sigma_w_rps[2];
    const float x = vb[0], y = vb[1], z = vb[2];
    const float d2 = dt * dt;
    const float Sv[6] = {d2 * (sv[0] * sv[0] + a1 * z * z + a2 * y * y), -d2 * a2 * x * y, -d2 * a1 * x * z,
                         d2 * (sv[1] * sv[1] + a0 * z * z + a2 * x * x), -d2 * a0 * y * z,
                         d2 * (sv[2] * sv[2] + a0 * y * y + a1 * x * x)};
    sym3_sandwich(Rm, Sv, Q);
    mat3_vec(Rm, vb, dp);
    for (int c = 0; c < 3; c++) {
        dp[c] *= dt;
    }
}

/* the packed lower Cholesky factor of a 3x3 covariance that may be singular (the airplane's: no
 * noise across its heading's plane): a zero pivot drops its column */
static void chol3_psd(const float Q[6], float L[6])
{
    L[0] = sqrtf(fmaxf(Q[0], 0.0f));
    L[1] = L[0] > 0.0f ? Q[1] / L[0] : 0.0f;
    L[3] = L[0] > 0.0f ? Q[2] / L[0] : 0.0f;
    L[2] = sqrtf(fmaxf(Q[3] - L[1] * L[1], 0.0f));
    L[4] = L[2] > 0.0f ? (Q[4] - L[3] * L[1]) / L[2] : 0.0f;
    L[5] = sqrtf(fmaxf(Q[5] - L[3] * L[3] - L[4] * L[4], 0.0f));
}

/* ---- FastSLAM 2.0's pose Gaussian: mean (p, R), covariance S over [dp, dtheta] (R_true =
 * R exp([dtheta]x)), the whole 6 x 6 (row stride 6) at the start of the dense array --------------- */
#define SG(pt, i, j) ((pt)->P[(i) * 6 + (j)]) /* full 6 x 6 at the start of the dense array */

/* the position's covariance (packed): FastSLAM 2.0's pose Gaussian's, else the dense filter's */
static void pos_block(const lslam3_filter_t *f, const lslam3_particle_t *pt, float out[6])
{
    if (f->prm.variant == LSLAM3_FASTSLAM2) {
        for (int c = 0; c < 3; c++) {
            for (int d = c; d < 3; d++) {
                out[lslam_sym_index(3, c, d)] = SG(pt, c, d);
            }
        }
    } else {
        block(pt->P, 0u, out);
    }
}

/* [a]x */
static void skew(const float a[3], float K[9])
{
    const float k[9] = {0.0f, -a[2], a[1], a[2], 0.0f, -a[0], -a[1], a[0], 0.0f};
    memcpy(K, k, sizeof(k));
}

/* a pose Gaussian over dt: the mean (p, R) with the measured controls, the covariance S over
 * [dp, dtheta] (full 6 x 6) <- Phi S Phi^T + noise with Phi = [[I, -dt R [Rh v]x], [0, dR^T]] (Rh
 * the half turn, dR the whole, in the body frame) and the noise blockdiag(Q, dt^2 diag(sw^2)):
 * FastSLAM 2.0's pose, and L-SLAM's position with its rotation deviation (rotation proposal) */
static void gauss_motion(lslam3_filter_t *f, lslam3_particle_t *pt, float dt, float S[6][6])
{
    const lslam3_params_t *prm = &f->prm;
    float vb[3];
    float sv[3];
    float wm[3];
    controls(f, vb, sv, wm);
    float Rm[9];
    float dp[3];
    float Q[6];
    translation(f, pt->R, dt, Rm, dp, Q);
    float R0[9];
    memcpy(R0, pt->R, sizeof(R0));
    turn(f, pt->R, wm, dt);
    for (int c = 0; c < 3; c++) {
        pt->x[c] += dp[c];
    }
    /* B = -dt R0 [Rh v]x, Rh v = R0^T Rm v; D = dR^T = R^T R0 */
    float mv[3];
    mat3_vec(Rm, vb, mv);
    float hv[3];
    mat3_tvec(R0, mv, hv);
    float K[9];
    skew(hv, K);
    float B[9];
    mat3_mul(R0, K, B);
    for (int i = 0; i < 9; i++) {
        B[i] *= -dt;
    }
    float D[9];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            D[3 * i + j] = pt->R[i] * R0[j] + pt->R[3 + i] * R0[3 + j] + pt->R[6 + i] * R0[6 + j];
        }
    }
    /* T = Phi S: rows 0..2 = S_p. + B S_theta., rows 3..5 = D S_theta. */
    float T[6][6];
    for (int j = 0; j < 6; j++) {
        for (int i = 0; i < 3; i++) {
            float a = S[i][j];
            float d = 0.0f;
            for (int k = 0; k < 3; k++) {
                a += B[3 * i + k] * S[3 + k][j];
                d += D[3 * i + k] * S[3 + k][j];
            }
            T[i][j] = a;
            T[3 + i][j] = d;
        }
    }
    /* Phi S Phi^T = T Phi^T: columns 0..2 = T_.p + T_.theta B^T, 3..5 = T_.theta D^T */
    float U[6][6];
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < 3; j++) {
            float a = T[i][j];
            float d = 0.0f;
            for (int k = 0; k < 3; k++) {
                a += T[i][3 + k] * B[3 * j + k];
                d += T[i][3 + k] * D[3 * j + k];
            }
            U[i][j] = a;
            U[i][3 + j] = d;
        }
    }
    for (int c = 0; c < 3; c++) {
        for (int d = 0; d < 3; d++) {
            U[c][d] += Q[c <= d ? lslam_sym_index(3, c, d) : lslam_sym_index(3, d, c)];
        }
        const float sw = prm->motion == LSLAM3_MOTION_AIRPLANE && c == 2 ? 0.0f : prm->sigma_w_rps[c];
        U[3 + c][3 + c] += dt * dt * sw * sw;
    }
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < 6; j++) {
            S[i][j] = 0.5f * (U[i][j] + U[j][i]);
        }
        /* Phi S Phi^T in float can round a variance that is ~0 (no noise across the motion) to
         * a negative denormal (found by fuzz_ingest3): 0 is its floor, as after a scan */
        if (S[i][i] < 0.0f) {
            S[i][i] = 0.0f;
            f->cnt.psd_repairs++;
        }
    }
}

static void motion_fs2(lslam3_filter_t *f, lslam3_particle_t *pt, float dt)
{
    float S[6][6];
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < 6; j++) {
            S[i][j] = SG(pt, i, j);
        }
    }
    gauss_motion(f, pt, dt, S);
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < 6; j++) {
            SG(pt, i, j) = S[i][j];
        }
    }
}

/* L-SLAM with the rotation proposal: the rotation's mean with the measured rates, its deviation
 * a Gaussian (Seta) correlated with the position (Cpe); the position's block of the dense filter
 * gains what the deviation turns into (its cross-covariances with the landmarks do not move: the
 * deviation is independent of them until the scan) */
static void motion_prop(lslam3_filter_t *f, lslam3_particle_t *pt, float dt)
{
    float S[6][6];
    for (int c = 0; c < 3; c++) {
        for (int d = 0; d < 3; d++) {
            S[c][d] = lslam_dkf_get(pt->P, DIM3, (uint32_t)c, (uint32_t)d);
            S[c][3 + d] = pt->Cpe[3 * c + d];
            S[3 + d][c] = pt->Cpe[3 * c + d];
            S[3 + c][3 + d] = pt->Seta[c <= d ? lslam_sym_index(3, c, d) : lslam_sym_index(3, d, c)];
        }
    }
    gauss_motion(f, pt, dt, S);
    for (int c = 0; c < 3; c++) {
        for (int d = 0; d < 3; d++) {
            pt->Cpe[3 * c + d] = S[c][3 + d];
        }
        for (int d = c; d < 3; d++) {
            LSLAM_DKF(pt->P, DIM3, c, d) = S[c][d];
            pt->Seta[lslam_sym_index(3, c, d)] = S[3 + c][3 + d];
        }
    }
}

/* one particle over dt with the held control. L-SLAM and FastSLAM 1.0: the rates drawn
 * (eq. 33) and the rotation turned by them; the translation (translation()) kept in the dense
 * filter as mean and covariance (L-SLAM), or drawn from it (FastSLAM 1.0). FastSLAM 2.0: the
 * pose Gaussian (motion_fs2). */
static void motion(lslam3_filter_t *f, lslam3_particle_t *pt, float dt)
{
    const lslam3_params_t *prm = &f->prm;
    if (prm->variant == LSLAM3_FASTSLAM2) {
        motion_fs2(f, pt, dt);
        return;
    }
    if (prm->rotation_proposal != 0u && prm->variant <= LSLAM3_EXACT) {
        motion_prop(f, pt, dt);
        return;
    }
    float vb[3];
    float sv[3];
    float w[3];
    controls(f, vb, sv, w);
    const int nw = prm->motion == LSLAM3_MOTION_AIRPLANE ? 2 : 3;
    for (int i = 0; i < nw; i++) {
        w[i] += prm->sigma_w_rps[i] * lslam_rng_normal(&f->rng);
    }
    float Rm[9];
    float dp[3];
    float Q[6];
    translation(f, pt->R, dt, Rm, dp, Q);
    for (int c = 0; c < 3; c++) {
        pt->x[c] += dp[c];
    }
    if (prm->variant == LSLAM3_FASTSLAM1) {
        /* FastSLAM: the translation drawn too, from the same N(dt Rm v, Q) */
        float L[6];
        chol3_psd(Q, L);
        const float g[3] = {lslam_rng_normal(&f->rng), lslam_rng_normal(&f->rng), lslam_rng_normal(&f->rng)};
        pt->x[0] += L[0] * g[0];
        pt->x[1] += L[1] * g[0] + L[2] * g[1];
        pt->x[2] += L[3] * g[0] + L[4] * g[1] + L[5] * g[2];
    } else {
        for (int c = 0; c < 3; c++) {
            for (int d = c; d < 3; d++) {
                const float q = Q[lslam_sym_index(3, c, d)];
                LSLAM_DKF(pt->P, DIM3, c, d) += q;
            }
        }
    }
    turn(f, pt->R, w, dt);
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
            motion(f, &f->particle[i], dt);
        }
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
            if (f->prm.variant == LSLAM3_FASTSLAM2) { /* the rotation known: its rows out of the Gaussian */
                for (int a = 0; a < 6; a++) {
                    for (int b = 3; b < 6; b++) {
                        SG(pt, a, b) = 0.0f;
                        SG(pt, b, a) = 0.0f;
                    }
                }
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

/* resampling's copy: the rotation, the used part of the dense filter, the landmark table */
static void copy_particle(void *ctx, uint16_t dst, uint16_t src)
{
    lslam3_filter_t *f = ((const step_ctx_t *)ctx)->f;
    lslam3_particle_t *d = &f->particle[dst];
    const lslam3_particle_t *s = &f->particle[src];
    const int fs2 = f->prm.variant == LSLAM3_FASTSLAM2;
    const uint16_t n = fs2 ? 6u : dim(s); /* FastSLAM 2.0: its pose Gaussian (6 x 6) */
    memcpy(d->R, s->R, sizeof(d->R));
    memcpy(d->x, s->x, (size_t)n * sizeof(float));
    memcpy(d->P, s->P, (fs2 ? 36u : lslam_dkf_rows_size(DIM3, n)) * sizeof(float));
    memcpy(d->slot_lm, s->slot_lm, (size_t)s->n_active * sizeof(uint16_t));
    memcpy(d->lm, s->lm, (size_t)s->n_lm * sizeof(lslam3_landmark_t));
    memcpy(d->Seta, s->Seta, sizeof(d->Seta));
    memcpy(d->Cpe, s->Cpe, sizeof(d->Cpe));
    d->n_active = s->n_active;
    d->n_lm = s->n_lm;
}

/* the landmark with id, or n_lm (absent; always for LSLAM_ID_UNKNOWN). O(L) */
static uint16_t find(const lslam3_particle_t *pt, uint32_t id)
{
    for (uint16_t l = 0; l < pt->n_lm && id != LSLAM_ID_UNKNOWN; l++) {
        if (pt->lm[l].id == id) {
            return l;
        }
    }
    return pt->n_lm;
}

/* observation k against landmark l: Mahalanobis^2 and log-likelihood of the innovation
 * y = z - (theta - p); in the dense filter S = P_tt - P_tp - P_pt + P_pp + Q, frozen
 * S = P_l + P_pp + Q (its correlation with the robot dropped when it was frozen). With `far` set
 * (unknown association) a pair certainly beyond far (d2 >= |y|^2 / trace S > far) is not
 * evaluated: returns 1 as for an invalid one; 0 = valid. O(1) */
static int eval_fs(const lslam3_filter_t *f, const lslam3_particle_t *pt, uint16_t k, uint16_t l, float far,
                   float *d2, float *ll);

/* sampled association, first the marginal (S, y: d2 for the gate and the new-landmark test, and
 * ll): 1 when S is not positive definite (invalid), 0 when the pair is no candidate (d2 beyond
 * the gate: its ll is not used, nothing more to compute), 2 for a candidate */
static int drawn_marginal(const lslam3_filter_t *f, const float S[6], const float y[3], float *d2, float *ll)
{
    if (gauss3_eval(S, y, d2, ll) != 0) {
        return 1;
    }
    return *d2 < f->prm.gate_chi2 ? 2 : 0;
}

/* a candidate's ll given the drawn robot position (y + shift, cov + Q_k + Sx: the ranking),
 * unless that covariance is not positive definite (float rounding of the conditioning: the
 * marginal ll kept) */
static void drawn_rank(const lslam3_filter_t *f, uint16_t k, const float y[3], const float shift[3], const float cov[6],
                       const float *Sx, float *ll)
{
    float Sc[6];
    float yc[3];
    for (int q = 0; q < 6; q++) {
        Sc[q] = cov[q] + f->Q[k][q] + (Sx != NULL ? Sx[q] : 0.0f);
    }
    for (int c = 0; c < 3; c++) {
        yc[c] = y[c] + shift[c];
    }
    float d2c;
    float llc;
    if (gauss3_eval(Sc, yc, &d2c, &llc) == 0) {
        *ll = llc;
    }
}

/* the rotation proposal's part of observation k's z = theta - p + J eta given the robot: Cx =
 * Cov(J eta, p) = J Cpe^T, and its own variance Sx = J Seta J^T */
static void eta_given_robot(const lslam3_filter_t *f, const lslam3_particle_t *pt, uint16_t k, float Cx[9], float Sx[6])
{
    const float *J = f->Jeta[k];
    for (size_t c = 0; c < 3u; c++) {
        for (size_t d = 0; d < 3u; d++) {
            float v = 0.0f;
            for (size_t q = 0; q < 3u; q++) {
                v += J[3u * c + q] * pt->Cpe[3u * d + q];
            }
            Cx[3u * c + d] = v;
        }
    }
    sym3_sandwich(J, pt->Seta, Sx);
}

static int eval(const lslam3_filter_t *f, const lslam3_particle_t *pt, uint16_t k, uint16_t l, float far, float *d2,
                float *ll)
{
    if (f->prm.variant >= LSLAM3_FASTSLAM1) {
        return eval_fs(f, pt, k, l, far, d2, ll);
    }
    const float *P = pt->P;
    const lslam3_landmark_t *lm = &pt->lm[l];
    const float *Se = f->Seta_z[k];
    const int prop = f->prm.rotation_proposal != 0u;
    float y[3];
    float S[6] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    const float *rr[3]; /* the robot's rows: rr[c][j] = P(c, j), j >= c */
    for (int c = 0; c < 3; c++) {
        rr[c] = lslam_dkf_row_base(P, DIM3, (uint32_t)c);
    }
    if (lm->slot != LSLAM_NONE) {
        const uint16_t a = slot_index(lm->slot);
        for (int c = 0; c < 3; c++) {
            y[c] = f->z[k][c] - (pt->x[a + c] - pt->x[c]);
        }
        const float *ra[3]; /* ra[c][j] = P(a + c, j), j >= a + c */
        for (int c = 0; c < 3; c++) {
            ra[c] = lslam_dkf_row_base(P, DIM3, a + (uint32_t)c);
        }
        if (far > 0.0f) {
            float tr = prop ? Se[0] + Se[3] + Se[5] : 0.0f;
            for (int c = 0; c < 3; c++) {
                tr += ra[c][a + c] - 2.0f * rr[c][a + c] + rr[c][c] + f->Q[k][lslam_sym_index(3, c, c)];
            }
            if (y[0] * y[0] + y[1] * y[1] + y[2] * y[2] > far * tr) {
                return 1;
            }
        }
        for (int c = 0; c < 3; c++) {
            for (int d = c; d < 3; d++) {
                const int q = lslam_sym_index(3, c, d);
                S[q] = ra[c][a + d] - rr[d][a + c] - rr[c][a + d] + rr[c][d] + f->Q[k][q] + (prop ? Se[q] : 0.0f);
            }
        }
        /* sampled association: -1 not drawn, else drawn_marginal's 1 / 0 / 2 */
        const int m = f->adraw.on != 0u ? drawn_marginal(f, S, y, d2, ll) : -1;
        if (m == 2) {
            /* a candidate, ranked by the likelihood given the drawn position */
            float Cx[9];
            float Sx[6];
            if (prop) {
                eta_given_robot(f, pt, k, Cx, Sx);
            }
            float shift[3];
            float Sc[6];
            lslam_dkf_given_robot(P, DIM3, 3, a, prop ? Cx : NULL, f->adraw.dp, f->adraw.w, f->adraw.Pi, shift, Sc);
            drawn_rank(f, k, y, shift, Sc, prop ? Sx : NULL, ll);
            return 0;
        }
        if (m >= 0) {
            return m; /* invalid, or no candidate: the marginal's d2 and ll are all it needs */
        }
    } else {
        for (int c = 0; c < 3; c++) {
            y[c] = f->z[k][c] - (lm->m[c] - pt->x[c]);
        }
        for (int c = 0; c < 3; c++) {
            for (int d = c; d < 3; d++) {
                const int q = lslam_sym_index(3, c, d);
                S[q] = lm->P[q] + rr[c][d] + f->Q[k][q] + (prop ? Se[q] : 0.0f);
            }
        }
        if (far > 0.0f && y[0] * y[0] + y[1] * y[1] + y[2] * y[2] > far * (S[0] + S[3] + S[5])) {
            return 1;
        }
        const int m = f->adraw.on != 0u && lslam_dkf_independent(3, lm->Pdep) ? drawn_marginal(f, S, y, d2, ll) : -1;
        if (m == 2) {
            /* frozen from a known pose: independent of the robot (only the deviation's part is
             * correlated with it); one whose correlation was dropped at freezing keeps its
             * marginal ll (how it moves with the drawn position is unknown) */
            float Cx[9] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
            float Sx[6];
            if (prop) {
                eta_given_robot(f, pt, k, Cx, Sx);
            }
            float shift[3];
            float Sc[6];
            lslam_dkf_given_robot_c(3, Cx, lm->P, f->adraw.dp, f->adraw.w, f->adraw.Pi, shift, Sc);
            drawn_rank(f, k, y, shift, Sc, prop ? Sx : NULL, ll);
            return 0;
        }
        if (m >= 0) {
            return m; /* invalid, or no candidate: the marginal's d2 and ll are all it needs */
        }
    }
    return gauss3_eval(S, y, d2, ll);
}

/* ---- FastSLAM 1.0 (variant fastslam1): the landmark EKFs in the measurement's space -------- */

/* the measurement noise of observation k in its own space: diag(sd^2, saz^2, sel^2) for a
 * spherical scan, the point's covariance otherwise */
static void meas_noise(const lslam3_filter_t *f, uint16_t k, float Rn[6])
{
    if (f->scan_sph != 0u) {
        const lslam3_params_t *prm = &f->prm;
        const float r[6] = {prm->sigma_range_m * prm->sigma_range_m, 0.0f, 0.0f, prm->sigma_az_rad * prm->sigma_az_rad,
                            0.0f, prm->sigma_el_rad * prm->sigma_el_rad};
        memcpy(Rn, r, sizeof(r));
    } else {
        memcpy(Rn, f->pts[k].Q, 6 * sizeof(float));
    }
}

/* innovation y, Jacobian H (with respect to the landmark), noise Rn and S of observation k
 * against landmark l from the particle's pose: range, azimuth and elevation (eqs. 7-8, model3.c),
 * or the body-frame point R^T (theta - p) (H = R^T); -1 when the landmark sits on the pose or
 * straight above it */
static int innov_fs(const lslam3_filter_t *f, const lslam3_particle_t *pt, uint16_t k, uint16_t l, float y[3],
                    float H[9], float Rn[6], float S[6], float Hx[18])
{
    const lslam3_landmark_t *lm = &pt->lm[l];
    const float dw[3] = {lm->m[0] - pt->x[0], lm->m[1] - pt->x[1], lm->m[2] - pt->x[2]};
    float q[3];
    mat3_tvec(pt->R, dw, q);
    float Jq[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}; /* d h / d q */
    if (f->scan_sph != 0u) {
        float h[3];
        if (lslam_sph_predict(pt->x, pt->R, lm->m, h, H) != LSLAM_OK) {
            return -1;
        }
        const lslam3_obs_t *o = &f->sph[k];
        y[0] = o->range_m - h[0];
        y[1] = wrap_pi(o->az_rad - h[1]);
        y[2] = o->el_rad - h[2];
        mat3_mul(H, pt->R, Jq); /* H = Jq R^T */
    } else {
        for (int c = 0; c < 3; c++) {
            y[c] = f->pts[k].z[c] - q[c];
            for (int d = 0; d < 3; d++) {
                H[3 * c + d] = pt->R[3 * d + c];
            }
        }
    }
    if (Hx != NULL) {
        /* d h / d [dp, dtheta] = [-H, Jq [q]x] (q = R^T (theta - p) turns by + q x dtheta) */
        float K[9];
        skew(q, K);
        float JK[9];
        mat3_mul(Jq, K, JK);
        for (int r = 0; r < 3; r++) {
            for (int c = 0; c < 3; c++) {
                Hx[6 * r + c] = -H[3 * r + c];
                Hx[6 * r + 3 + c] = JK[3 * r + c];
            }
        }
    }
    meas_noise(f, k, Rn);
    lslam_ekf_innov_cov(3, lm->P, H, Rn, S);
    return 0;
}

/* S += Hx Sg Hx^T (the pose Gaussian's part) */
static void add_pose_cov(const lslam3_particle_t *pt, const float Hx[18], float S[6])
{
    float HS[3][6];
    for (int r = 0; r < 3; r++) {
        for (int j = 0; j < 6; j++) {
            float v = 0.0f;
            for (int k = 0; k < 6; k++) {
                v += Hx[6 * r + k] * SG(pt, k, j);
            }
            HS[r][j] = v;
        }
    }
    for (int r = 0; r < 3; r++) {
        for (int c = r; c < 3; c++) {
            float v = 0.0f;
            for (int k = 0; k < 6; k++) {
                v += HS[r][k] * Hx[6 * c + k];
            }
            S[lslam_sym_index(3, r, c)] += v;
        }
    }
}

/* FastSLAM's evaluation; with `far` a pair whose world-frame distance is beyond 4 far times the
 * trace of its first-order world covariance is cut unevaluated (a generous margin on the
 * measurement-space d2, which agrees with the world-frame one to first order) */
static int eval_fs(const lslam3_filter_t *f, const lslam3_particle_t *pt, uint16_t k, uint16_t l, float far,
                   float *d2, float *ll)
{
    const lslam3_landmark_t *lm = &pt->lm[l];
    if (far > 0.0f) {
        float e2 = 0.0f;
        for (int c = 0; c < 3; c++) {
            const float e = lm->m[c] - pt->x[c] - f->z[k][c];
            e2 += e * e;
        }
        if (e2 > 4.0f * far * (lm->P[0] + lm->P[3] + lm->P[5] + f->Q[k][0] + f->Q[k][3] + f->Q[k][5])) {
            return 1;
        }
    }
    float y[3];
    float H[9];
    float Rn[6];
    float S[6];
    float Hx[18] = {0.0f};
    const int fs2 = f->prm.variant == LSLAM3_FASTSLAM2;
    if (innov_fs(f, pt, k, l, y, H, Rn, S, fs2 ? Hx : NULL) != 0) {
        return -1;
    }
    if (fs2) {
        add_pose_cov(pt, Hx, S);
    }
    return gauss3_eval(S, y, d2, ll);
}

typedef struct {
    lslam3_filter_t *f;
    lslam3_particle_t *pt;
} claim_ctx_t;

/* a landmark seen in this scan is taken; else it is now */
static int claim(void *ctx, uint16_t l, uint32_t *id)
{
    claim_ctx_t *c = ctx;
    lslam3_landmark_t *lm = &c->pt->lm[l];
    if (lm->last_seen == c->f->scan) {
        return 0;
    }
    lm->last_seen = c->f->scan;
    *id = lm->id;
    return 1;
}

/* the scan's association for one particle (assoc.c): every landmark evaluated (those certainly
 * beyond both thresholds cut after a few operations), or the one with the observation's id;
 * resolved over the scan; the rest decided new or ignored. Returns the matches, listed in
 * as.mlist by likelihood. O(m L) */
static uint16_t associate(lslam3_filter_t *f, lslam3_particle_t *pt, const lslam3_point_t *obs, uint16_t n)
{
    if (n > LSLAM3_MAX_OBS) { /* checked by the call; the bound again for the compiler */
        n = LSLAM3_MAX_OBS;
    }
    const lslam3_params_t *prm = &f->prm;
    lslam_assoc_t *as = &f->as;
    const float far = prm->new_chi2; /* >= gate_chi2 */
    /* unknown association: the candidates ranked at a position drawn from the particle's filter */
    f->adraw.on = (uint8_t)(prm->sampled_association != 0u && prm->known_association == 0u &&
                         prm->variant <= LSLAM3_EXACT &&
                         lslam_dkf_draw_robot(pt->P, DIM3, 3, &f->rng, f->adraw.dp, f->adraw.w, f->adraw.Pi) == 0);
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
                l0 = find(pt, obs[k].id);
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
            }
        }
        lslam_assoc_obs_end(as);
    }
    claim_ctx_t cc = {f, pt};
    f->adraw.on = 0u;
    return lslam_assoc_finish(as, n, claim, &cc, prm->new_chi2, prm->max_updates, &f->cnt.conflicts, &f->cnt.ignored,
                              &f->cnt.capped, NULL);
}

/* ---- the active set (bounded variant) -------------------------------------------------------- */

/* swap slot u with the last slot, then drop the last one (marginalises it out). O(n) */
static void slot_drop(lslam3_particle_t *pt, uint16_t u)
{
    const uint16_t last = (uint16_t)(pt->n_active - 1u);
    if (u != last) {
        lslam_dkf_swap(pt->x, pt->P, DIM3, dim(pt), 3, slot_index(u), slot_index(last));
        const uint16_t moved = pt->slot_lm[last];
        pt->slot_lm[u] = moved;
        pt->lm[moved].slot = u;
    }
    pt->n_active = last;
}

/* freeze the landmark of slot u: keep its mean, marginal and robot-explained part, drop its
 * cross-covariances. O(n) */
static void slot_freeze(lslam3_filter_t *f, lslam3_particle_t *pt, uint16_t u)
{
    const uint16_t a = slot_index(u);
    lslam3_landmark_t *lm = &pt->lm[pt->slot_lm[u]];
    memcpy(lm->m, &pt->x[a], sizeof(lm->m));
    block(pt->P, a, lm->P);
    lslam_dkf_dep(pt->P, DIM3, 3, a, lm->P, lm->Pdep);
    slot_drop(pt, u);
    lm->slot = LSLAM_NONE;
    f->cnt.frozen++;
}

/* a free slot, in the bounded variant by freezing the least recently seen landmark not seen in
 * this scan when the active set is full; LSLAM_NONE when there is none */
static uint16_t slot_get(lslam3_filter_t *f, lslam3_particle_t *pt)
{
    const int bounded = f->prm.variant == LSLAM3_BOUNDED;
    const uint16_t cap = f->prm.variant >= LSLAM3_FASTSLAM1 ? 0u
                         : bounded                          ? f->prm.active_slots
                                                            : (uint16_t)LSLAM3_MAX_ACTIVE;
    if (pt->n_active < cap) {
        return pt->n_active;
    }
    uint16_t best = LSLAM_NONE;
    uint32_t oldest = f->scan;
    for (uint16_t u = 0; u < pt->n_active && bounded; u++) {
        const uint32_t ls = pt->lm[pt->slot_lm[u]].last_seen;
        if (ls < oldest) {
            oldest = ls;
            best = u;
        }
    }
    if (best == LSLAM_NONE) {
        return LSLAM_NONE;
    }
    slot_freeze(f, pt, best);
    return pt->n_active;
}

/* landmark l into slot u = n_active, its mean m and covariance C appended (densekf.h) */
static void slot_append(lslam3_particle_t *pt, uint16_t l, const float m[3], const float C[6], int correlated)
{
    lslam_dkf_append(pt->x, pt->P, DIM3, dim(pt), 3, m, C, correlated);
    pt->slot_lm[pt->n_active] = l;
    pt->lm[l].slot = pt->n_active;
    pt->n_active++;
}

/* frozen landmark l, observed by k, back into the dense filter by covariance intersection:
 * blockdiag(P_active / w, P_l + Pdep (1 / (1 - w) - 1)) bounds the unknown cross-covariance (split
 * CI: only the robot-explained part Pdep is unknown-correlated). -1 when no slot is free. O(n^2) */
static int reenter(lslam3_filter_t *f, lslam3_particle_t *pt, uint16_t k, uint16_t l)
{
    if (slot_get(f, pt) == LSLAM_NONE) {
        return -1;
    }
    const lslam3_params_t *prm = &f->prm;
    lslam3_landmark_t *lm = &pt->lm[l];
    const float *dep = prm->ci_split != 0u ? lm->Pdep : lm->P;
    /* none of it correlated with the active state (mapped from a known pose): re-entered exactly
     * (densekf.h) */
    float iv = 0.0f;
    if (!lslam_dkf_independent(3, dep)) {
        float Pp[6];
        block(pt->P, 0u, Pp);
        const float w = lslam_dkf_ci_weight(3, Pp, lm->P, dep, f->Q[k], prm->ci_w_min, prm->ci_w_max);
        lslam_dkf_scale(pt->P, DIM3, dim(pt), w);
        for (int q = 0; q < 9; q++) { /* the rotation proposal's deviation is on the active side */
            pt->Cpe[q] /= w;
            if (q < 6) {
                pt->Seta[q] /= w;
            }
        }
        iv = w / (1.0f - w);
    }
    float C[6];
    for (int q = 0; q < 6; q++) {
        C[q] = lm->P[q] + dep[q] * iv;
    }
    slot_append(pt, l, lm->m, C, 0);
    f->cnt.reentered++;
    return 0;
}

/* a new landmark theta = p + z from observation k: into a slot, correlated with the robot; in
 * the bounded variant with no slot, frozen with its marginal (FastSLAM: always, its EKF); else
 * (or the table full) counted in pool_full. Returns its index, or LSLAM_NONE. */
static uint16_t start(lslam3_filter_t *f, lslam3_particle_t *pt, uint16_t k)
{
    if (pt->n_lm >= LSLAM3_MAX_LANDMARKS) {
        f->cnt.pool_full++;
        return LSLAM_NONE;
    }
    const float *z = f->z[k];
    const float *Q = f->Q[k];
    const uint16_t l = pt->n_lm;
    lslam3_landmark_t *lm = &pt->lm[l];
    const float m[3] = {pt->x[0] + z[0], pt->x[1] + z[1], pt->x[2] + z[2]};
    if (slot_get(f, pt) != LSLAM_NONE) {
        slot_append(pt, l, m, Q, 1);
    } else if (f->prm.variant != LSLAM3_EXACT) {
        /* frozen (FastSLAM: its EKF; the sampled pose has no covariance, so P = Q) */
        memcpy(lm->m, m, sizeof(m));
        pos_block(f, pt, lm->Pdep);
        for (int q = 0; q < 6; q++) {
            lm->P[q] = lm->Pdep[q] + Q[q];
        }
        lm->slot = LSLAM_NONE;
    } else {
        f->cnt.pool_full++;
        return LSLAM_NONE;
    }
    lm->last_seen = f->scan;
    pt->n_lm++;
    f->cnt.new_landmarks++;
    return l;
}

/* FastSLAM 2.0's proposal (Montemerlo et al. 2003, in 6-DoF): the pose Gaussian updated by
 * each matched observation in turn (an EKF, relinearised at the moved mean; the rotation moved
 * by R exp([dtheta]x)), the weight the product of the predictive densities; then, when the scan
 * has a match or a new landmark, the pose drawn from it and the scan's world-frame points redone
 * at the drawn pose. -1 on a numeric fault (the particle then weighs nothing). */
static int proposal_fs2(lslam3_filter_t *f, lslam3_particle_t *pt, float *logw, uint16_t n, uint16_t nm)
{
    const lslam_assoc_t *as = &f->as;
    for (uint16_t i = 0; i < nm; i++) {
        const uint16_t k = as->mlist[i];
        float y[3];
        float H[9];
        float Rn[6];
        float S[6];
        float Hx[18] = {0.0f};
        if (innov_fs(f, pt, k, as->match[k], y, H, Rn, S, Hx) != 0) {
            continue;
        }
        add_pose_cov(pt, Hx, S);
        float Si[6];
        const float det = sym3_inv(S, Si);
        if (!(det > 0.0f)) {
            return -1;
        }
        *logw += gauss3_ll(sym3_quad(Si, y), det);
        /* SH = Sg Hx^T (6 x 3), K = SH Si, mean += K y, Sg -= SH Si SH^T */
        float SH[6][3];
        for (int r = 0; r < 6; r++) {
            for (int c = 0; c < 3; c++) {
                float v = 0.0f;
                for (int q = 0; q < 6; q++) {
                    v += SG(pt, r, q) * Hx[6 * c + q];
                }
                SH[r][c] = v;
            }
        }
        float Sf[3][3];
        for (int c = 0; c < 3; c++) {
            for (int d = 0; d < 3; d++) {
                Sf[c][d] = Si[c <= d ? lslam_sym_index(3, c, d) : lslam_sym_index(3, d, c)];
            }
        }
        float K[6][3];
        float delta[6];
        for (int r = 0; r < 6; r++) {
            delta[r] = 0.0f;
            for (int c = 0; c < 3; c++) {
                K[r][c] = SH[r][0] * Sf[0][c] + SH[r][1] * Sf[1][c] + SH[r][2] * Sf[2][c];
            }
            delta[r] = K[r][0] * y[0] + K[r][1] * y[1] + K[r][2] * y[2];
            if (!isfinite(delta[r])) {
                return -1; /* before anything moved: the mean and rotation stay as they were */
            }
        }
        for (int r = 0; r < 6; r++) {
            for (int c = 0; c < 6; c++) {
                SG(pt, r, c) -= K[r][0] * SH[c][0] + K[r][1] * SH[c][1] + K[r][2] * SH[c][2];
            }
        }
        for (int c = 0; c < 3; c++) {
            pt->x[c] += delta[c];
        }
        lslam_r3_rotate_body(pt->R, &delta[3]);
    }
    int any = nm > 0u;
    for (uint16_t k = 0; k < n && !any; k++) {
        any = as->decision[k] == LSLAM_DEC_NEW;
    }
    if (!any) {
        return 0; /* the pose stays a Gaussian */
    }
    /* draw [dp, dtheta] ~ N(0, Sg): a Cholesky factor whose zero pivots drop their column */
    float L[6][6];
    memset(L, 0, sizeof(L));
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j <= i; j++) {
            float v = 0.5f * (SG(pt, i, j) + SG(pt, j, i));
            for (int q = 0; q < j; q++) {
                v -= L[i][q] * L[j][q];
            }
            if (i == j) {
                L[i][i] = sqrtf(fmaxf(v, 0.0f));
            } else {
                L[i][j] = L[j][j] > 0.0f ? v / L[j][j] : 0.0f;
            }
        }
    }
    float g[6];
    for (int i = 0; i < 6; i++) {
        g[i] = lslam_rng_normal(&f->rng);
    }
    float d[6];
    for (int i = 0; i < 6; i++) {
        d[i] = 0.0f;
        for (int j = 0; j <= i; j++) {
            d[i] += L[i][j] * g[j];
        }
    }
    if (!(isfinite(d[0]) && isfinite(d[1]) && isfinite(d[2]) && isfinite(d[3]) && isfinite(d[4]) && isfinite(d[5]))) {
        return -1;
    }
    for (int c = 0; c < 3; c++) {
        pt->x[c] += d[c];
    }
    lslam_r3_rotate_body(pt->R, &d[3]);
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < 6; j++) {
            SG(pt, i, j) = 0.0f;
        }
    }
    for (uint16_t k = 0; k < n; k++) {
        mat3_vec(pt->R, f->pts[k].z, f->z[k]);
        sym3_sandwich(pt->R, f->pts[k].Q, f->Q[k]);
    }
    return 0;
}

/* L-SLAM's rotation proposal (the planar heading proposal in 3-D): the deviation eta of the
 * particle's rotation since the last scan (R_true = R exp([eta]x), N(0, Seta), correlated with the
 * position by Cpe) has a posterior given the matched observations z = theta - p + J eta
 * (J = [z]x R); the particle is weighed by their predictive density (eta marginalised), eta drawn
 * from that posterior (component by component, each conditioned on the ones drawn) and the filter
 * conditioned on it and updated, in the cheaper of two exact orders (densekf.h): eta drawn first
 * from the stacked innovation, or the dense filter augmented with it, updated and conditioned.
 * The rotation is then turned by eta and the scan's world-frame points redone at the drawn
 * rotation. Frozen landmarks matched re-enter first. -1 on a numeric fault. */
static int proposal_lslam(lslam3_filter_t *f, lslam3_particle_t *pt, float *logw, uint16_t n, uint16_t nm)
{
    lslam_assoc_t *as = &f->as;
    uint16_t used = 0;
    for (uint16_t i = 0; i < nm; i++) {
        const uint16_t k = as->mlist[i];
        const uint16_t l = as->match[k];
        if (pt->lm[l].slot == LSLAM_NONE && reenter(f, pt, k, l) != 0) {
            f->cnt.dense_full++;
            as->decision[k] = LSLAM_DEC_IGNORE; /* weighs p0 below */
            continue;
        }
        as->mlist[used++] = k;
    }
    float Se[9];
    for (int c = 0; c < 3; c++) {
        for (int d = 0; d < 3; d++) {
            Se[3 * c + d] = pt->Seta[c <= d ? lslam_sym_index(3, c, d) : lslam_sym_index(3, d, c)];
        }
    }
    /* the matches' blocks, relative positions, noises and derivatives by the deviation (-[z]x R),
     * in the layout of the dense passes */
    for (uint16_t i = 0; i < used; i++) {
        const uint16_t k = as->mlist[i];
        f->ua[i] = slot_index(pt->lm[as->match[k]].slot);
        for (int q = 0; q < 3; q++) {
            f->uz[3 * i + q] = f->z[k][q];
        }
        for (int q = 0; q < 6; q++) {
            f->uQ[6 * i + q] = f->Q[k][q];
        }
        for (int q = 0; q < 9; q++) {
            f->uJ[9 * i + q] = -f->Jeta[k][q];
        }
    }
    float eta[3] = {0.0f, 0.0f, 0.0f};
    if (lslam_dkf_eta_first(3, 3, used, dim(pt))) {
        /* eta drawn first from the stacked innovation, the state then updated without it */
        f->cnt.eta_first++;
        float mu[3];
        float Sig[9];
        const float ll = lslam_dkf_eta_posterior(pt->x, pt->P, DIM3, 3, 3, Se, pt->Cpe, used, f->ua, f->uz, f->uQ, f->uJ,
                                                 f->W, mu, Sig);
        if (isnan(ll)) {
            return -1;
        }
        *logw += ll;
        lslam_dkf_eta_draw(3, mu, Sig, &f->rng, eta);
        lslam_dkf_eta_condition_prior(pt->x, pt->P, DIM3, 3, 3, Se, pt->Cpe, eta);
        for (size_t i = 0; i < used; i++) { /* the observations given the drawn deviation */
            for (size_t c = 0; c < 3; c++) {
                const float *Jc = &f->uJ[9 * i + 3 * c];
                f->uz[3 * i + c] += Jc[0] * eta[0] + Jc[1] * eta[1] + Jc[2] * eta[2];
            }
        }
        if (isnan(lslam_dkf_update_all(pt->x, pt->P, DIM3, dim(pt), 3, used, f->ua, f->uz, f->uQ, NULL, 0, 0, f->M, f->G,
                                       DIM3, NULL, NULL))) {
            return -1;
        }
        f->cnt.updates += used;
    } else {
        /* the state augmented with eta, updated, then conditioned on the draw */
        const uint16_t e0 = dim(pt);
        const uint16_t ne = (uint16_t)(e0 + 3u);
        lslam_dkf_eta_append(pt->x, pt->P, DIM3, e0, 3, 3, Se, pt->Cpe);
        const float ll = lslam_dkf_update_all(pt->x, pt->P, DIM3, ne, 3, used, f->ua, f->uz, f->uQ, f->uJ, 3, 1, f->M,
                                              f->G, DIM3, &f->rng, eta);
        if (isnan(ll)) {
            return -1;
        }
        *logw += ll;
        f->cnt.updates += used;
    }
    if (!(isfinite(eta[0]) && isfinite(eta[1]) && isfinite(eta[2]))) {
        return -1;
    }
    lslam_r3_rotate_body(pt->R, eta);
    memset(pt->Seta, 0, sizeof(pt->Seta));
    memset(pt->Cpe, 0, sizeof(pt->Cpe));
    /* the points at the drawn rotation, for the new landmarks and the ignored ones' p0 */
    for (uint16_t k = 0; k < n; k++) {
        if (as->decision[k] == LSLAM_DEC_NEW || as->decision[k] == LSLAM_DEC_IGNORE) {
            mat3_vec(pt->R, f->pts[k].z, f->z[k]);
            sym3_sandwich(pt->R, f->pts[k].Q, f->Q[k]);
        }
    }
    return 0;
}

/* the check after a particle's scan (every exit of it, a fault's too), the planar filter's
 * (densekf.h) over the dense state and over every frozen or EKF landmark: every negative variance
 * (float rounding) set to 0 and counted in psd_repairs - 0 is the floor, not the planar filter's
 * 1e-12, since a zero variance is legitimate here (the known start pose); -1 when a value is not
 * finite (the particle faults). O(n + L) */
static int check_particle(lslam3_filter_t *f, lslam3_particle_t *pt)
{
    const float lo = 0.0f;
    int ok = 1;
    for (int q = 0; q < 9; q++) {
        ok = ok && isfinite(pt->R[q]) && isfinite(pt->Cpe[q]) && (q >= 6 || isfinite(pt->Seta[q]));
    }
    if (f->prm.variant <= LSLAM3_EXACT) {
        ok = lslam_dkf_check(pt->x, pt->P, DIM3, dim(pt), lo, &f->cnt.psd_repairs) == 0 && ok;
    } else if (f->prm.variant == LSLAM3_FASTSLAM2) {
        /* the pose Gaussian [p, rotation deviation] after its proposal: the dense filters'
         * check (lslam_dkf_check) on its full 6 x 6 */
        for (int i = 0; i < 6; i++) {
            float *dg = &SG(pt, i, i);
            ok = ok && isfinite(pt->x[i]) && isfinite(*dg);
            if (*dg < lo) {
                *dg = lo;
                f->cnt.psd_repairs++;
            }
        }
    } else {
        ok = ok && isfinite(pt->x[0]) && isfinite(pt->x[1]) && isfinite(pt->x[2]);
    }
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
            if (*d < lo) {
                *d = lo;
                f->cnt.psd_repairs++;
            }
        }
    }
    return ok ? 0 : -1;
}

/* one particle's scan: the observations in the world at the particle's rotation (eqs. 37, 39),
 * associated; the matched ones update the dense filter in order of likelihood (a frozen one
 * re-entering first); each observation no landmark explained weighs p0 (the density at
 * new_chi2), and a new one starts a landmark theta = p + z; in the bounded variant with a window
 * the landmarks unseen for active_window scans are then frozen */
static void observe_particle(lslam3_filter_t *f, lslam3_particle_t *pt, float *logw, uint16_t n)
{
    const lslam3_params_t *prm = &f->prm;
    const lslam3_point_t *obs = f->pts;
    const int prop = prm->rotation_proposal != 0u && prm->variant <= LSLAM3_EXACT;
    for (uint16_t k = 0; k < n; k++) {
        mat3_vec(pt->R, obs[k].z, f->z[k]);
        sym3_sandwich(pt->R, obs[k].Q, f->Q[k]);
        if (prop) {
            /* J = [z]x R and the deviation's part of S: J Seta J^T - Cpe J^T - J Cpe^T */
            float K[9];
            skew(f->z[k], K);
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
    const uint16_t nm = associate(f, pt, obs, n);
    const lslam_assoc_t *as = &f->as;
    if (prm->variant == LSLAM3_FASTSLAM2 && proposal_fs2(f, pt, logw, n, nm) != 0) {
        for (int i = 0; i < 6; i++) {
            for (int j = 0; j < 6; j++) {
                SG(pt, i, j) = 0.0f;
            }
        }
        lslam_pf_fault(logw, &f->cnt.numeric_faults);
        return;
    }
    if (prop && proposal_lslam(f, pt, logw, n, nm) != 0) {
        memset(pt->Seta, 0, sizeof(pt->Seta));
        memset(pt->Cpe, 0, sizeof(pt->Cpe));
        lslam_pf_fault(logw, &f->cnt.numeric_faults);
        return;
    }
    for (uint16_t i = 0; i < nm && !prop; i++) {
        const uint16_t k = as->mlist[i];
        const uint16_t l = as->match[k];
        if (prm->variant >= LSLAM3_FASTSLAM1) {
            float y[3];
            float H[9];
            float Rn[6];
            float S[6];
            lslam3_landmark_t *lm = &pt->lm[l];
            const float ll = innov_fs(f, pt, k, l, y, H, Rn, S, NULL) == 0
                                 ? lslam_ekf_update(3, lm->m, lm->P, y, H, Rn, S)
                                 : NAN;
            if (isnan(ll)) {
                lslam_pf_fault(logw, &f->cnt.numeric_faults);
                return;
            }
            if (prm->variant == LSLAM3_FASTSLAM1) {
                *logw += ll; /* FastSLAM 2.0 weighed the proposal's predictive densities */
            }
            f->cnt.updates++;
            continue;
        }
        if (pt->lm[l].slot == LSLAM_NONE && reenter(f, pt, k, l) != 0) {
            f->cnt.dense_full++; /* every slot holds a landmark seen in this scan */
            continue;
        }
        const float ll = lslam_dkf_update(pt->x, pt->P, DIM3, dim(pt), 3, slot_index(pt->lm[l].slot), f->z[k],
                                          f->Q[k], NULL, 0, f->M, f->G, DIM3);
        if (isnan(ll)) {
            lslam_pf_fault(logw, &f->cnt.numeric_faults);
            return;
        }
        *logw += ll;
        f->cnt.updates++;
    }
    for (uint16_t k = 0; k < n; k++) {
        const uint8_t d = as->decision[k];
        if (d != LSLAM_DEC_NEW && d != LSLAM_DEC_IGNORE) {
            continue;
        }
        /* p0 in the variant's measurement space */
        float Rn[6];
        if (prm->variant >= LSLAM3_FASTSLAM1) {
            meas_noise(f, k, Rn);
        } else {
            memcpy(Rn, f->Q[k], sizeof(Rn));
        }
        *logw += gauss3_ll(prm->new_chi2, sym3_det(Rn));
        if (d == LSLAM_DEC_IGNORE) {
            continue;
        }
        const int known = prm->known_association != 0u && obs[k].id != LSLAM_ID_UNKNOWN;
        if (known && find(pt, obs[k].id) < pt->n_lm) {
            /* an id seen twice in one scan, the first starting its landmark: the second one
             * cannot be told apart from it; ignored (it weighed p0 above) */
            f->cnt.ignored++;
            continue;
        }
        const uint16_t l = start(f, pt, k);
        if (l == LSLAM_NONE) {
            continue;
        }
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
        pt->lm[l].id = id;
    }
    if (prm->variant == LSLAM3_BOUNDED && prm->active_window > 0u) {
        for (uint16_t u = pt->n_active; u-- > 0u;) {
            if (f->scan - pt->lm[pt->slot_lm[u]].last_seen >= prm->active_window) {
                slot_freeze(f, pt, u);
            }
        }
    }
}

static void step_observe(void *ctx, uint16_t i, float *logw, int live)
{
    const step_ctx_t *c = ctx;
    /* n was checked against LSLAM3_MAX_OBS by the call; the bound again for the compiler */
    const uint16_t n = c->n <= LSLAM3_MAX_OBS ? c->n : (uint16_t)LSLAM3_MAX_OBS;
    if (live) {
        observe_particle(c->f, &c->f->particle[i], logw, n);
        if (check_particle(c->f, &c->f->particle[i]) != 0 && isfinite(*logw)) {
            lslam_pf_fault(logw, &c->f->cnt.numeric_faults);
        }
    }
}

/* the scan in f->pts (checked): motion up to t_us, then the particle set's step */
static lslam_status_t observe_points(lslam3_filter_t *f, int64_t t_us, uint16_t n)
{
    const lslam_status_t st = advance(f, t_us);
    if (st != LSLAM_OK) {
        return st;
    }
    f->scan++;
    step_ctx_t ctx = {f, n};
    int all_faulted;
    float ess;
    if (lslam_pf_step(&f->pf, &f->rng, step_observe, copy_particle, &ctx, f->prm.resample_ess_frac,
                      &f->cnt.numeric_faults, &all_faulted, &ess)) {
        f->cnt.resamples++;
    }
    f->cnt.scans++;
    return LSLAM_OK;
}

/* the common checks of a scan call; LSLAM_OK to go on */
static lslam_status_t scan_args(lslam3_filter_t *f, const void *obs, uint16_t n)
{
    if (f == NULL || (obs == NULL && n > 0u)) {
        return LSLAM_ERR_ARG;
    }
    if (f->initialised == 0u) {
        return LSLAM_ERR_STATE;
    }
    if (n > LSLAM3_MAX_OBS) {
        f->cnt.rejected_inputs++;
        return LSLAM_ERR_CAPACITY;
    }
    return LSLAM_OK;
}

static lslam_status_t refuse(lslam3_filter_t *f, lslam_status_t st)
{
    f->cnt.rejected_inputs++;
    return st;
}

lslam_status_t lslam3_observe(lslam3_filter_t *f, int64_t t_us, const lslam3_obs_t *obs, uint16_t n)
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
    return observe_points(f, t_us, n);
}

lslam_status_t lslam3_observe_points(lslam3_filter_t *f, int64_t t_us, const lslam3_point_t *pts, uint16_t n)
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
    memcpy(f->pts, pts, (size_t)n * sizeof(*pts));
    f->scan_sph = 0u;
    return observe_points(f, t_us, n);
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

lslam_status_t lslam3_landmark(const lslam3_filter_t *f, uint16_t particle, uint16_t i, float m[3], float P[6],
                               uint32_t *id)
{
    if (!valid(f, particle) || i >= f->particle[particle].n_lm) {
        return LSLAM_ERR_ARG;
    }
    const lslam3_particle_t *pt = &f->particle[particle];
    const lslam3_landmark_t *lm = &pt->lm[i];
    if (lm->slot != LSLAM_NONE) {
        const uint16_t a = slot_index(lm->slot);
        if (m != NULL) {
            memcpy(m, &pt->x[a], 3 * sizeof(float));
        }
        if (P != NULL) {
            block(pt->P, a, P);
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

lslam_status_t lslam3_particle(const lslam3_filter_t *f, uint16_t particle, float p[3], float P[6], float R[9])
{
    if (!valid(f, particle)) {
        return LSLAM_ERR_ARG;
    }
    const lslam3_particle_t *pt = &f->particle[particle];
    if (p != NULL) {
        memcpy(p, pt->x, 3 * sizeof(float));
    }
    if (P != NULL) {
        pos_block(f, pt, P);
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

const lslam3_counters_t *lslam3_counters(const lslam3_filter_t *f)
{
    return f != NULL ? &f->cnt : NULL;
}
