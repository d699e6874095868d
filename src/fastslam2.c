/* FastSLAM 2.0 (Montemerlo et al. 2003): between scans the pose stays a Gaussian (the mean with
 * the measured controls, the covariance through the Jacobians); at a scan it is sampled from the
 * proposal that includes the scan's matched observations, then each landmark's 2x2 EKF
 * (lmekf.c) is updated from the sampled pose. Cost per scan and particle: O(m c). */
#include <string.h>

#include "lmekf.h"

/* the pose Gaussian of the measured controls: pose, the position block {xx, xy, yy} and the
 * heading's variance and covariances {pp, xp, yp} of Ppose {xx, xy, xp, yy, yp, pp} - the model of
 * L-SLAM's heading proposal (lslam_proposal_interval, pre-integrated: lslam_interval_t) */
static int fs2_pre_integrates(const lslam_params_t *prm)
{
    (void)prm;
    return 1;
}

/* where P {xx, xy, yy} and h {pp, xp, yp} sit in Ppose {xx, xy, xp, yy, yp, pp} */
static const uint8_t k_pos[3] = {0u, 1u, 3u};
static const uint8_t k_head[3] = {5u, 2u, 4u};

static void fs2_gauss_get(const lslam_filter_t *f, const lslam_particle_t *pt, float pose[3], float P[3], float h[3])
{
    (void)f;
    for (int i = 0; i < 3; i++) {
        pose[i] = pt->pose[i];
        P[i] = pt->Ppose[k_pos[i]];
        h[i] = pt->Ppose[k_head[i]];
    }
}

static void fs2_gauss_set(lslam_filter_t *f, lslam_particle_t *pt, const float pose[3], const float P[3],
                          const float h[3])
{
    (void)f;
    for (int i = 0; i < 3; i++) {
        pt->pose[i] = pose[i];
        pt->Ppose[k_pos[i]] = P[i];
        pt->Ppose[k_head[i]] = h[i];
    }
}

/* one motion step (a heading given from outside: filter.c sets it after the step) */
static void fs2_motion(lslam_filter_t *f, lslam_particle_t *pt, float dt, const float *phi_given)
{
    lslam_interval_t iv;
    memset(&iv, 0, sizeof(iv));
    lslam_interval_add(&f->prm, &iv, dt, f->v_mps, f->u1);
    float pose[3];
    float P[3];
    float h[3];
    fs2_gauss_get(f, pt, pose, P, h);
    lslam_interval_apply(&iv, pose, P, h);
    fs2_gauss_set(f, pt, pose, P, h);
    (void)phi_given;
}

/* x ~ N(pose, S) for a 3x3 packed covariance (S may be singular: a tiny jitter) */
static void sample_pose(lslam_filter_t *f, float pose[3], const float *S)
{
    float L[6];
    sym3_chol_jitter(S, 1e-9f, L);
    const float n0 = lslam_rng_normal(&f->rng);
    const float n1 = lslam_rng_normal(&f->rng);
    const float n2 = lslam_rng_normal(&f->rng);
    pose[0] += L[0] * n0;
    pose[1] += L[1] * n0 + L[2] * n1;
    pose[2] = wrap_pi(pose[2] + L[3] * n0 + L[4] * n1 + L[5] * n2);
}

/* a numeric fault part way through a scan: the particle is dead until resampling, but when every
 * particle faults (a weight reset) it carries on, so the half-updated pose Gaussian is dropped */
static void fs2_fault(lslam_filter_t *f, lslam_particle_t *pt, float *logw)
{
    for (int i = 0; i < 6; i++) {
        pt->Ppose[i] = 0.0f;
    }
    lslam_particle_fault(f, logw);
}

static void fs2_observe(lslam_filter_t *f, lslam_particle_t *pt, float *logw, const lslam_obs_t *obs, uint16_t n)
{
    lslam_scratch_t *sc = &f->scratch;
    lslam_obs_place(f, pt->pose[2], pt->pose[0], pt->pose[1], n);
    const uint16_t nm = lslam_associate(f, pt, obs, n, (const float (*)[2])sc->wpt, lslam_lmekf_eval2, NULL);
    /* proposal: sequential EKF updates of the pose Gaussian, relinearised at each observation;
     * the weight is the product of the predictive likelihoods (Montemerlo et al. 2003) */
    float *Sg = pt->Ppose;
    for (uint16_t i = 0; i < nm; i++) {
        const uint16_t k = sc->as.mlist[i];
        float y[2];
        float Ht[4];
        float Hx[6];
        float S[3];
        float Si[3];
        if (lslam_lmekf_innov(f, pt, k, sc->as.match[k], y, Ht, Hx, S) != 0) {
            continue;
        }
        sym3_sandwich23_add(Hx, Sg, S);
        const float det = sym2_inv(S, Si);
        if (!(det > 0.0f)) {
            fs2_fault(f, pt, logw);
            return;
        }
        *logw += gauss_ll(sym2_quad(Si, y[0], y[1]), det);
        /* K = Sg Hx^T Si (3x2); mean += K y; Sg -= K S K^T = (Sg Hx^T) Si (Sg Hx^T)^T */
        float P[3][3];
        sym3_unpack(Sg, P);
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
        pt->pose[2] = wrap_pi(pt->pose[2] + K[2][0] * y[0] + K[2][1] * y[1]);
        Sg[0] -= K[0][0] * PH[0][0] + K[0][1] * PH[0][1];
        Sg[1] -= K[0][0] * PH[1][0] + K[0][1] * PH[1][1];
        Sg[2] -= K[0][0] * PH[2][0] + K[0][1] * PH[2][1];
        Sg[3] -= K[1][0] * PH[1][0] + K[1][1] * PH[1][1];
        Sg[4] -= K[1][0] * PH[2][0] + K[1][1] * PH[2][1];
        Sg[5] -= K[2][0] * PH[2][0] + K[2][1] * PH[2][1];
    }
    int any = nm > 0u;
    for (uint16_t k = 0; k < n && !any; k++) {
        any = sc->as.decision[k] == DEC_NEW;
    }
    /* nothing matched or new: the pose stays a Gaussian (ignored observations still weigh p0 and
     * the tentative landmarks still get their negative evidence below, as in every filter) */
    if (any) {
        sample_pose(f, pt->pose, Sg);
        for (int i = 0; i < 6; i++) {
            Sg[i] = 0.0f;
        }
        for (uint16_t i = 0; i < nm; i++) {
            const uint16_t k = sc->as.mlist[i];
            if (isnan(lslam_lmekf_update(f, pt, k, sc->as.match[k]))) {
                fs2_fault(f, pt, logw);
                return;
            }
        }
        lslam_obs_place(f, pt->pose[2], pt->pose[0], pt->pose[1], n); /* new landmarks from the sampled pose */
    }
    lslam_lmekf_unexplained(f, pt, logw, obs, n);
    lslam_lm_evidence(f, pt, NULL);
}

static uint16_t no_slots(const lslam_params_t *prm)
{
    (void)prm;
    return 0u;
}

const lslam_variant_t lslam_variant_fastslam2 = {
    .name = "fastslam2",
    .motion = fs2_motion,
    .observe = fs2_observe,
    .pre_integrates = fs2_pre_integrates,
    .gauss_get = fs2_gauss_get,
    .gauss_set = fs2_gauss_set,
    .pos_cov = lslam_lmekf_pose_cov,
    .slots = no_slots,
};
