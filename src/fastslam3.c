/* FastSLAM 1.0 and 2.0 in 6-DoF (internal3.h; Montemerlo et al. 2002, 2003) on the 6-DoF core's
 * particle set, association and landmark table: FastSLAM 1.0 draws the whole pose from the
 * motion model; FastSLAM 2.0 keeps it a Gaussian between scans and draws it at a scan from the
 * proposal that includes the scan's matched observations. Both then update one 3x3 EKF per
 * landmark (ekf.h, the planar FastSLAMs' too) in the measurement's own space: range, azimuth and
 * elevation with their Jacobians, or the body-frame point. Cost per particle and scan: O(m L). */
#include <string.h>

#include "ekf.h"
#include "internal3.h"
#include "lslam/model3.h"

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

/* FastSLAM 1.0: the rates drawn (eq. 33), the translation drawn from N(dt Rm v, Q) too */
static void fs1_motion(lslam3_filter_t *f, lslam3_particle_t *pt, float dt)
{
    float Q[6];
    float w[3];
    lslam3_sampled_step(f, pt, dt, Q, w);
    float L[6];
    chol3_psd(Q, L);
    const float g[3] = {lslam_rng_normal(&f->rng), lslam_rng_normal(&f->rng), lslam_rng_normal(&f->rng)};
    pt->x[0] += L[0] * g[0];
    pt->x[1] += L[1] * g[0] + L[2] * g[1];
    pt->x[2] += L[3] * g[0] + L[4] * g[1] + L[5] * g[2];
    lslam3_turn(f, pt->R, w, dt);
}

/* FastSLAM 2.0: the pose Gaussian of the measured controls */
static void fs2_motion(lslam3_filter_t *f, lslam3_particle_t *pt, float dt)
{
    float S[6][6];
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < 6; j++) {
            S[i][j] = SG(pt, i, j);
        }
    }
    lslam3_gauss_motion(f, pt, dt, S);
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < 6; j++) {
            SG(pt, i, j) = S[i][j];
        }
    }
}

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
        lslam3_skew(q, K);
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
                   int fs2, float *d2, float *ll)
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
    if (innov_fs(f, pt, k, l, y, H, Rn, S, fs2 ? Hx : NULL) != 0) {
        return -1;
    }
    if (fs2) {
        add_pose_cov(pt, Hx, S);
    }
    return gauss3_eval(S, y, d2, ll);
}

/* FastSLAM 1.0's evaluation from the particle's pose; 2.0's with its pose Gaussian in S too */
static int eval_fs1(const lslam3_filter_t *f, const lslam3_particle_t *pt, uint16_t k, uint16_t l, float far,
                    float *d2, float *ll)
{
    return eval_fs(f, pt, k, l, far, 0, d2, ll);
}

static int eval_fs2(const lslam3_filter_t *f, const lslam3_particle_t *pt, uint16_t k, uint16_t l, float far,
                    float *d2, float *ll)
{
    return eval_fs(f, pt, k, l, far, 1, d2, ll);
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
    lslam3_place_unexplained(f, pt, n); /* the new landmarks from the drawn pose */
    return 0;
}

/* each matched landmark's EKF updated from the particle's (drawn) pose; FastSLAM 1.0 is weighed
 * by their likelihoods (2.0 was, by its proposal's predictive densities) */
static int fs_updates(lslam3_filter_t *f, lslam3_particle_t *pt, float *logw, uint16_t nm, int weigh)
{
    const lslam_assoc_t *as = &f->as;
    for (uint16_t i = 0; i < nm; i++) {
        const uint16_t k = as->mlist[i];
        const uint16_t l = as->match[k];
        float y[3];
        float H[9];
        float Rn[6];
        float S[6];
        lslam3_landmark_t *lm = &pt->lm[l];
        const float ll = innov_fs(f, pt, k, l, y, H, Rn, S, NULL) == 0 ? lslam_ekf_update(3, lm->m, lm->P, y, H, Rn, S)
                                                                      : NAN;
        if (isnan(ll)) {
            return -1;
        }
        if (weigh) {
            *logw += ll;
        }
        f->cnt.updates++;
    }
    return 0;
}

/* a new landmark's EKF at m with the marginal Q[k] and the pose's covariance */
static int fs_start(lslam3_filter_t *f, lslam3_particle_t *pt, uint16_t l, const float m[3], uint16_t k)
{
    float Pdep[6];
    f->variant->pos_cov(f, pt, Pdep);
    lslam3_record(f, pt, l, m, Pdep, k);
    return 0;
}

static void fs1_observe(lslam3_filter_t *f, lslam3_particle_t *pt, float *logw, uint16_t n)
{
    lslam3_place(f, pt, n, 0);
    const uint16_t nm = lslam3_associate(f, pt, n, eval_fs1, NULL);
    (void)lslam3_revisit(f, pt, logw, nm, NULL, NULL); /* a sampled position: no variance to add */
    if (fs_updates(f, pt, logw, nm, 1) != 0) {
        lslam_pf_fault(logw, &f->cnt.numeric_faults);
        return;
    }
    lslam3_unexplained(f, pt, logw, n, meas_noise, fs_start);
}

static void fs2_observe(lslam3_filter_t *f, lslam3_particle_t *pt, float *logw, uint16_t n)
{
    lslam3_place(f, pt, n, 0);
    const uint16_t nm = lslam3_associate(f, pt, n, eval_fs2, NULL);
    uint32_t young_id;
    float r2;
    if (lslam3_revisit(f, pt, logw, nm, &young_id, &r2) != 0) {
        for (int c = 0; c < 3; c++) { /* the shift's variance on the pose Gaussian's position */
            SG(pt, c, c) += r2;
        }
    }
    if (proposal_fs2(f, pt, logw, n, nm) != 0) {
        for (int i = 0; i < 6; i++) {
            for (int j = 0; j < 6; j++) {
                SG(pt, i, j) = 0.0f;
            }
        }
        lslam_pf_fault(logw, &f->cnt.numeric_faults);
        return;
    }
    if (fs_updates(f, pt, logw, nm, 0) != 0) {
        lslam_pf_fault(logw, &f->cnt.numeric_faults);
        return;
    }
    lslam3_unexplained(f, pt, logw, n, meas_noise, fs_start);
}

/* a sampled pose: finite */
static int fs1_check(lslam3_filter_t *f, lslam3_particle_t *pt)
{
    (void)f;
    return isfinite(pt->x[0]) && isfinite(pt->x[1]) && isfinite(pt->x[2]) ? 0 : -1;
}

/* the sampled pose finite (its rotation is checked by the filter) and the pose Gaussian
 * [p, rotation deviation] after its proposal: the dense filters' check (lslam_dkf_check) on its
 * full 6 x 6 (the position is all of x that FastSLAM uses: x[3..] is not its state) */
static int fs2_check(lslam3_filter_t *f, lslam3_particle_t *pt)
{
    int ok = fs1_check(f, pt) == 0;
    for (int i = 0; i < 6; i++) {
        float *dg = &SG(pt, i, i);
        ok = ok && isfinite(*dg);
        if (*dg < 0.0f) {
            *dg = 0.0f;
            f->cnt.psd_repairs++;
        }
    }
    return ok ? 0 : -1;
}

/* a sampled pose carries no covariance */
static void fs1_pos_cov(const lslam3_filter_t *f, const lslam3_particle_t *pt, float out[6])
{
    (void)f;
    (void)pt;
    memset(out, 0, 6 * sizeof(float));
}

static void fs2_pos_cov(const lslam3_filter_t *f, const lslam3_particle_t *pt, float out[6])
{
    (void)f;
    for (int c = 0; c < 3; c++) {
        for (int d = c; d < 3; d++) {
            out[lslam_sym_index(3, c, d)] = SG(pt, c, d);
        }
    }
}

static void fs2_pos_cov_set(lslam3_particle_t *pt, const float in[6])
{
    for (int c = 0; c < 3; c++) {
        for (int d = c; d < 3; d++) {
            SG(pt, c, d) = SG(pt, d, c) = in[lslam_sym_index(3, c, d)];
        }
    }
}

static void fs1_copy_size(const lslam3_particle_t *pt, size_t *nx, size_t *nP)
{
    (void)pt;
    *nx = 3u;
    *nP = 0u;
}

/* the position and the pose Gaussian (6 x 6) */
static void fs2_copy_size(const lslam3_particle_t *pt, size_t *nx, size_t *nP)
{
    (void)pt;
    *nx = 3u;
    *nP = 36u;
}

/* the rotation known: its rows out of the pose Gaussian */
static void fs2_rotation_given(lslam3_particle_t *pt)
{
    for (int a = 0; a < 6; a++) {
        for (int b = 3; b < 6; b++) {
            SG(pt, a, b) = 0.0f;
            SG(pt, b, a) = 0.0f;
        }
    }
}

const lslam3_variant_t lslam3_variant_fastslam1 = {
    .motion = fs1_motion,
    .observe = fs1_observe,
    .check = fs1_check,
    .pos_cov = fs1_pos_cov,
    .copy_size = fs1_copy_size,
};
const lslam3_variant_t lslam3_variant_fastslam2 = {
    .motion = fs2_motion,
    .observe = fs2_observe,
    .check = fs2_check,
    .pos_cov = fs2_pos_cov,
    .pos_cov_set = fs2_pos_cov_set,
    .copy_size = fs2_copy_size,
    .rotation_given = fs2_rotation_given,
};
