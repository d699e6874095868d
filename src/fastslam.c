/* FastSLAM 1.0 and 2.0 (Montemerlo et al.) on the shared pools, PRNG, association and
 * resampling. Per landmark a 2x2 EKF with the range-bearing Jacobians. See docs/algorithm.md. */
#include "internal.h"

void lslam_sample_control(lslam_filter_t *f, float *v, float *s)
{
    const float nv = lslam_rng_normal(&f->rng);
    const float ns = lslam_rng_normal(&f->rng);
    *v = f->v_mps + f->prm.sigma_v_mps * nv;
    float st = f->steer_rad + f->prm.sigma_steer_rad * ns;
    if (st > LSLAM_MAX_STEER_RAD) {
        st = LSLAM_MAX_STEER_RAD;
    } else if (st < -LSLAM_MAX_STEER_RAD) {
        st = -LSLAM_MAX_STEER_RAD;
    }
    *s = st;
}

void lslam_translation_given(const lslam_params_t *prm, float phi, float dt, float v, float s, float dphi,
                             float u[2], float Q[3])
{
    /* linearisation at the measured controls: heading increment a^T d, translation B d for the
     * control deviation d = (dv, ds) ~ N(0, diag(sv^2, ss^2)) */
    float g[2];
    float w;
    float dg[5];
    (void)lslam_car_rates(&prm->car, phi, s, g, &w, dg);
    const float a0 = dt * w;
    const float a1 = dt * v * dg[4];
    const float B[2][2] = {{dt * g[0], dt * v * dg[2]}, {dt * g[1], dt * v * dg[3]}};
    const float vv = prm->sigma_v_mps * prm->sigma_v_mps;
    const float vs = prm->sigma_steer_rad * prm->sigma_steer_rad;
    const float Sa0 = vv * a0;
    const float Sa1 = vs * a1;
    /* the neglected bilinear term dt dv w'(s) ds of the heading increment, as noise of eta:
     * without it a near-zero steering makes eta look informative about dv when it is not */
    const float r = dt * dt * dg[4] * dg[4] * vv * vs;
    const float saa = a0 * Sa0 + a1 * Sa1 + r;
    /* d | (heading increment) ~ N(k eta, Sigma - Sa Sa^T / saa), eta = dphi - dphi(measured) */
    float m0 = 0.0f;
    float m1 = 0.0f;
    float C00 = vv;
    float C01 = 0.0f;
    float C11 = vs;
    if (prm->condition_translation != 0u && saa > 1e-18f) {
        const float eta = dphi - dt * v * w;
        m0 = Sa0 / saa * eta;
        m1 = Sa1 / saa * eta;
        C00 -= Sa0 * Sa0 / saa;
        C01 -= Sa0 * Sa1 / saa;
        C11 -= Sa1 * Sa1 / saa;
    }
    u[0] = dt * v * g[0] + B[0][0] * m0 + B[0][1] * m1;
    u[1] = dt * v * g[1] + B[1][0] * m0 + B[1][1] * m1;
    /* Q = B C B^T + slip */
    const float BC00 = B[0][0] * C00 + B[0][1] * C01;
    const float BC01 = B[0][0] * C01 + B[0][1] * C11;
    const float BC10 = B[1][0] * C00 + B[1][1] * C01;
    const float BC11 = B[1][0] * C01 + B[1][1] * C11;
    const float slip = prm->slip_m2ps * dt;
    Q[0] = BC00 * B[0][0] + BC01 * B[0][1] + slip;
    Q[1] = BC00 * B[1][0] + BC01 * B[1][1];
    Q[2] = BC10 * B[1][0] + BC11 * B[1][1] + slip;
    if (Q[0] < 0.0f) Q[0] = 0.0f; /* rounding of the rank-one difference */
    if (Q[2] < 0.0f) Q[2] = 0.0f;
}

float lslam_lslam_motion(lslam_filter_t *f, float phi, float dt, const float *dphi_given, float u[2],
                         float Q[3])
{
    const lslam_params_t *prm = &f->prm;
    /* the particle's control hypothesis and its heading increment (the sampled part), or the
     * increment given by an external heading */
    float dphi;
    if (dphi_given != NULL) {
        dphi = *dphi_given;
    } else {
        float vi;
        float si;
        lslam_sample_control(f, &vi, &si);
        float gi[2];
        float wi;
        (void)lslam_car_rates(&prm->car, phi, si, gi, &wi, NULL);
        dphi = dt * vi * wi;
    }
    lslam_translation_given(prm, phi, dt, f->v_mps, f->steer_rad, dphi, u, Q);
    return dphi;
}

float lslam_log_p0(const lslam_filter_t *f, float det_meas)
{
    return gauss_ll(f->prm.new_chi2, det_meas);
}

/* FastSLAM 1.0: the whole pose drawn from the motion model (eq. 1 with sampled controls) */
void lslam_fs_motion(lslam_filter_t *f, lslam_particle_t *pt, float dt)
{
    float v;
    float s;
    lslam_sample_control(f, &v, &s);
    float g[2];
    float w;
    (void)lslam_car_rates(&f->prm.car, pt->pose[2], s, g, &w, NULL); /* range checked at init */
    const float slip = sqrtf(f->prm.slip_m2ps * dt);
    pt->pose[0] += dt * v * g[0] + slip * lslam_rng_normal(&f->rng);
    pt->pose[1] += dt * v * g[1] + slip * lslam_rng_normal(&f->rng);
    pt->pose[2] = lslam_wrap(pt->pose[2] + dt * v * w);
}

/* FastSLAM 2.0: the pose stays a Gaussian between scans (mean with the measured controls,
 * covariance through the Jacobians); it is sampled at the scan, from the proposal. */
void lslam_fs2_motion(lslam_filter_t *f, lslam_particle_t *pt, float dt)
{
    const float v = f->v_mps;
    float g[2];
    float w;
    float dg[5];
    (void)lslam_car_rates(&f->prm.car, pt->pose[2], f->steer_rad, g, &w, dg);
    /* Gx = I + [[0 0 a],[0 0 b],[0 0 0]], Gu = [[dt g0, c0],[dt g1, c1],[dt w, c2]] */
    const float a = dt * v * dg[0];
    const float b = dt * v * dg[1];
    const float gu[3][2] = {{dt * g[0], dt * v * dg[2]}, {dt * g[1], dt * v * dg[3]}, {dt * w, dt * v * dg[4]}};
    float *S = pt->Ppose; /* {xx, xy, xp, yy, yp, pp} */
    const float xx = S[0] + 2.0f * a * S[2] + a * a * S[5];
    const float xy = S[1] + a * S[4] + b * S[2] + a * b * S[5];
    const float xp = S[2] + a * S[5];
    const float yy = S[3] + 2.0f * b * S[4] + b * b * S[5];
    const float yp = S[4] + b * S[5];
    const float vv = f->prm.sigma_v_mps * f->prm.sigma_v_mps;
    const float vs = f->prm.sigma_steer_rad * f->prm.sigma_steer_rad;
    const float slip = f->prm.slip_m2ps * dt;
    S[0] = xx + vv * gu[0][0] * gu[0][0] + vs * gu[0][1] * gu[0][1] + slip;
    S[1] = xy + vv * gu[0][0] * gu[1][0] + vs * gu[0][1] * gu[1][1];
    S[2] = xp + vv * gu[0][0] * gu[2][0] + vs * gu[0][1] * gu[2][1];
    S[3] = yy + vv * gu[1][0] * gu[1][0] + vs * gu[1][1] * gu[1][1] + slip;
    S[4] = yp + vv * gu[1][0] * gu[2][0] + vs * gu[1][1] * gu[2][1];
    S[5] = S[5] + vv * gu[2][0] * gu[2][0] + vs * gu[2][1] * gu[2][1];
    pt->pose[0] += dt * v * g[0];
    pt->pose[1] += dt * v * g[1];
    pt->pose[2] = lslam_wrap(pt->pose[2] + dt * v * w);
}

/* innovation of observation k against landmark l from pose: y, Ht, landmark part of S */
static int fs_innov(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k, uint16_t l,
                    float y[2], float Ht[4], float Hx[6], float S[3])
{
    const lslam_landmark_t *lm = &pt->lm[l];
    float d;
    float b;
    if (lslam_rb_predict(pt->pose, lm->m[0], lm->m[1], &d, &b, Ht, Hx) != LSLAM_OK) {
        return -1;
    }
    y[0] = f->scratch.rb[k][0] - d;
    y[1] = lslam_wrap(f->scratch.rb[k][1] - b);
    /* S = Ht P Ht^T + R */
    const float *P = lm->P;
    const float a0 = Ht[0] * P[0] + Ht[1] * P[1];
    const float a1 = Ht[0] * P[1] + Ht[1] * P[2];
    const float b0 = Ht[2] * P[0] + Ht[3] * P[1];
    const float b1 = Ht[2] * P[1] + Ht[3] * P[2];
    const float sr = f->prm.sigma_range_m;
    const float sb = f->prm.sigma_bearing_rad;
    S[0] = a0 * Ht[0] + a1 * Ht[1] + sr * sr;
    S[1] = a0 * Ht[2] + a1 * Ht[3];
    S[2] = b0 * Ht[2] + b1 * Ht[3] + sb * sb;
    return 0;
}

/* add Hx Ppose Hx^T (pose uncertainty, FastSLAM 2.0) to S */
static void add_pose_term(const float Hx[6], const float *Pp, float S[3])
{
    const float P[3][3] = {{Pp[0], Pp[1], Pp[2]}, {Pp[1], Pp[3], Pp[4]}, {Pp[2], Pp[4], Pp[5]}};
    float A[2][3];
    for (int r = 0; r < 2; r++) {
        for (int c = 0; c < 3; c++) {
            A[r][c] = Hx[3 * r] * P[0][c] + Hx[3 * r + 1] * P[1][c] + Hx[3 * r + 2] * P[2][c];
        }
    }
    S[0] += A[0][0] * Hx[0] + A[0][1] * Hx[1] + A[0][2] * Hx[2];
    S[1] += A[0][0] * Hx[3] + A[0][1] * Hx[4] + A[0][2] * Hx[5];
    S[2] += A[1][0] * Hx[3] + A[1][1] * Hx[4] + A[1][2] * Hx[5];
}

static int fs1_eval(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k, uint16_t l,
                    float *d2, float *ll)
{
    float y[2];
    float Ht[4];
    float S[3];
    float Si[3];
    if (fs_innov(f, pt, k, l, y, Ht, NULL, S) != 0) {
        return -1;
    }
    const float det = sym2_inv(S, Si);
    if (!(det > 0.0f)) {
        return -1;
    }
    *d2 = sym2_quad(Si, y[0], y[1]);
    *ll = gauss_ll(*d2, det);
    return 0;
}

static int fs2_eval(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k, uint16_t l,
                    float *d2, float *ll)
{
    float y[2];
    float Ht[4];
    float Hx[6];
    float S[3];
    float Si[3];
    if (fs_innov(f, pt, k, l, y, Ht, Hx, S) != 0) {
        return -1;
    }
    add_pose_term(Hx, pt->Ppose, S);
    const float det = sym2_inv(S, Si);
    if (!(det > 0.0f)) {
        return -1;
    }
    *d2 = sym2_quad(Si, y[0], y[1]);
    *ll = gauss_ll(*d2, det);
    return 0;
}

/* EKF update of landmark l with observation k from the particle's pose (Joseph form);
 * returns the log-likelihood of the innovation, or NAN when the update is impossible */
static float lm_ekf_update(lslam_filter_t *f, lslam_particle_t *pt, uint16_t k, uint16_t l)
{
    float y[2];
    float Ht[4];
    float S[3];
    float Si[3];
    if (fs_innov(f, pt, k, l, y, Ht, NULL, S) != 0) {
        return NAN;
    }
    const float det = sym2_inv(S, Si);
    if (!(det > 0.0f)) {
        return NAN;
    }
    lslam_landmark_t *lm = &pt->lm[l];
    float *P = lm->P;
    /* PHt = P Ht^T (2x2), K = PHt Si */
    const float ph00 = P[0] * Ht[0] + P[1] * Ht[1];
    const float ph01 = P[0] * Ht[2] + P[1] * Ht[3];
    const float ph10 = P[1] * Ht[0] + P[2] * Ht[1];
    const float ph11 = P[1] * Ht[2] + P[2] * Ht[3];
    const float K00 = ph00 * Si[0] + ph01 * Si[1];
    const float K01 = ph00 * Si[1] + ph01 * Si[2];
    const float K10 = ph10 * Si[0] + ph11 * Si[1];
    const float K11 = ph10 * Si[1] + ph11 * Si[2];
    lm->m[0] += K00 * y[0] + K01 * y[1];
    lm->m[1] += K10 * y[0] + K11 * y[1];
    /* Joseph: (I - K H) P (I - K H)^T + K R K^T */
    const float A00 = 1.0f - (K00 * Ht[0] + K01 * Ht[2]);
    const float A01 = -(K00 * Ht[1] + K01 * Ht[3]);
    const float A10 = -(K10 * Ht[0] + K11 * Ht[2]);
    const float A11 = 1.0f - (K10 * Ht[1] + K11 * Ht[3]);
    const float B00 = A00 * P[0] + A01 * P[1];
    const float B01 = A00 * P[1] + A01 * P[2];
    const float B10 = A10 * P[0] + A11 * P[1];
    const float B11 = A10 * P[1] + A11 * P[2];
    const float rr = f->prm.sigma_range_m * f->prm.sigma_range_m;
    const float bb = f->prm.sigma_bearing_rad * f->prm.sigma_bearing_rad;
    P[0] = B00 * A00 + B01 * A01 + K00 * K00 * rr + K01 * K01 * bb;
    P[1] = B00 * A10 + B01 * A11 + K00 * K10 * rr + K01 * K11 * bb;
    P[2] = B10 * A10 + B11 * A11 + K10 * K10 * rr + K11 * K11 * bb;
    lslam_grid_move(f, pt, l, lm->m[0], lm->m[1]);
    return gauss_ll(sym2_quad(Si, y[0], y[1]), det);
}

static void relative_obs(lslam_filter_t *f, const lslam_particle_t *pt, uint16_t n)
{
    lslam_scratch_t *sc = &f->scratch;
    for (uint16_t k = 0; k < n; k++) {
        lslam_rb_to_rel(sc->rb[k][0], sc->rb[k][1], pt->pose[2], f->prm.sigma_range_m,
                        f->prm.sigma_bearing_rad, sc->z[k], sc->Q[k]);
        sc->z[k][0] += pt->pose[0]; /* world point */
        sc->z[k][1] += pt->pose[1];
    }
}

static void new_landmarks(lslam_filter_t *f, lslam_particle_t *pt, const lslam_obs_t *obs, uint16_t n)
{
    lslam_scratch_t *sc = &f->scratch;
    const float det_meas = f->prm.sigma_range_m * f->prm.sigma_range_m * f->prm.sigma_bearing_rad *
                           f->prm.sigma_bearing_rad;
    for (uint16_t k = 0; k < n; k++) {
        if (sc->decision[k] == DEC_IGNORE && f->prm.weigh_ignored != 0u) {
            pt->logw += lslam_log_p0(f, det_meas);
        }
        if (sc->decision[k] != DEC_NEW) {
            continue;
        }
        const uint16_t l = lslam_lm_add(f, pt, sc->z[k][0], sc->z[k][1], obs[k].id);
        if (l == LSLAM_NONE) {
            continue;
        }
        sc->lmid[k] = pt->lm[l].id;
        pt->lm[l].P[0] = sc->Q[k][0];
        pt->lm[l].P[1] = sc->Q[k][1];
        pt->lm[l].P[2] = sc->Q[k][2];
        pt->logw += lslam_log_p0(f, det_meas);
    }
}

void lslam_fs1_observe(lslam_filter_t *f, lslam_particle_t *pt, const lslam_obs_t *obs, uint16_t n)
{
    lslam_scratch_t *sc = &f->scratch;
    relative_obs(f, pt, n);
    const uint16_t nm = lslam_associate(f, pt, obs, n, (const float (*)[2])sc->z, fs1_eval);
    for (uint16_t i = 0; i < nm; i++) {
        const uint16_t k = sc->mlist[i];
        const float ll = lm_ekf_update(f, pt, k, sc->match[k]);
        if (isnan(ll)) {
            lslam_particle_fault(f, pt);
            return;
        }
        pt->logw += ll;
    }
    new_landmarks(f, pt, obs, n);
    lslam_lm_evidence(f, pt, NULL);
}

/* Cholesky sample x ~ N(mean, S) for a 3x3 packed covariance (S may be singular: a tiny jitter) */
static void sample_pose(lslam_filter_t *f, float pose[3], const float *S)
{
    const float e = 1e-9f;
    const float l00 = sqrtf(fmaxf(S[0], 0.0f) + e);
    const float l10 = S[1] / l00;
    const float l20 = S[2] / l00;
    const float l11 = sqrtf(fmaxf(S[3] - l10 * l10, 0.0f) + e);
    const float l21 = (S[4] - l20 * l10) / l11;
    const float l22 = sqrtf(fmaxf(S[5] - l20 * l20 - l21 * l21, 0.0f) + e);
    const float n0 = lslam_rng_normal(&f->rng);
    const float n1 = lslam_rng_normal(&f->rng);
    const float n2 = lslam_rng_normal(&f->rng);
    pose[0] += l00 * n0;
    pose[1] += l10 * n0 + l11 * n1;
    pose[2] = lslam_wrap(pose[2] + l20 * n0 + l21 * n1 + l22 * n2);
}

void lslam_fs2_observe(lslam_filter_t *f, lslam_particle_t *pt, const lslam_obs_t *obs, uint16_t n)
{
    lslam_scratch_t *sc = &f->scratch;
    relative_obs(f, pt, n);
    const uint16_t nm = lslam_associate(f, pt, obs, n, (const float (*)[2])sc->z, fs2_eval);
    /* proposal: sequential EKF updates of the pose Gaussian, relinearised at each observation;
     * the weight is the product of the predictive likelihoods (Montemerlo et al. 2003) */
    float *Sg = pt->Ppose;
    for (uint16_t i = 0; i < nm; i++) {
        const uint16_t k = sc->mlist[i];
        float y[2];
        float Ht[4];
        float Hx[6];
        float S[3];
        float Si[3];
        if (fs_innov(f, pt, k, sc->match[k], y, Ht, Hx, S) != 0) {
            continue;
        }
        add_pose_term(Hx, Sg, S);
        const float det = sym2_inv(S, Si);
        if (!(det > 0.0f)) {
            lslam_particle_fault(f, pt);
            return;
        }
        pt->logw += gauss_ll(sym2_quad(Si, y[0], y[1]), det);
        /* K = Sg Hx^T Si (3x2); mean += K y; Sg -= K S K^T = (Sg Hx^T) Si (Sg Hx^T)^T */
        const float P[3][3] = {{Sg[0], Sg[1], Sg[2]}, {Sg[1], Sg[3], Sg[4]}, {Sg[2], Sg[4], Sg[5]}};
        float PH[3][2];
        float K[3][2];
        for (int r = 0; r < 3; r++) {
            PH[r][0] = P[r][0] * Hx[0] + P[r][1] * Hx[1] + P[r][2] * Hx[2];
            PH[r][1] = P[r][0] * Hx[3] + P[r][1] * Hx[4] + P[r][2] * Hx[5];
            K[r][0] = PH[r][0] * Si[0] + PH[r][1] * Si[1];
            K[r][1] = PH[r][0] * Si[1] + PH[r][1] * Si[2];
        }
        pt->pose[0] += K[0][0] * y[0] + K[0][1] * y[1];
        pt->pose[1] += K[1][0] * y[0] + K[1][1] * y[1];
        pt->pose[2] = lslam_wrap(pt->pose[2] + K[2][0] * y[0] + K[2][1] * y[1]);
        Sg[0] -= K[0][0] * PH[0][0] + K[0][1] * PH[0][1];
        Sg[1] -= K[0][0] * PH[1][0] + K[0][1] * PH[1][1];
        Sg[2] -= K[0][0] * PH[2][0] + K[0][1] * PH[2][1];
        Sg[3] -= K[1][0] * PH[1][0] + K[1][1] * PH[1][1];
        Sg[4] -= K[1][0] * PH[2][0] + K[1][1] * PH[2][1];
        Sg[5] -= K[2][0] * PH[2][0] + K[2][1] * PH[2][1];
    }
    int any = nm > 0u;
    for (uint16_t k = 0; k < n && !any; k++) {
        any = sc->decision[k] == DEC_NEW;
    }
    if (!any) {
        return; /* nothing observed: the pose stays a Gaussian */
    }
    sample_pose(f, pt->pose, Sg);
    for (int i = 0; i < 6; i++) {
        Sg[i] = 0.0f;
    }
    for (uint16_t i = 0; i < nm; i++) {
        const uint16_t k = sc->mlist[i];
        if (isnan(lm_ekf_update(f, pt, k, sc->match[k]))) {
            lslam_particle_fault(f, pt);
            return;
        }
    }
    relative_obs(f, pt, n); /* new landmarks from the sampled pose */
    new_landmarks(f, pt, obs, n);
    lslam_lm_evidence(f, pt, NULL);
}
