/* FastSLAM 1.0 (Montemerlo et al. 2002) on the shared pools, random numbers, association and
 * resampling: the whole pose drawn from the motion model, a 2x2 EKF per landmark (lmekf.c).
 * Cost per scan and particle: O(m c) plus the association. See docs/algorithm.md. */
#include "lmekf.h"

/* the whole pose drawn from the motion model (eq. 1 or the rate model, with sampled controls) */
static void fs1_motion(lslam_filter_t *f, lslam_particle_t *pt, float dt, const float *phi_given)
{
    float v;
    float s;
    lslam_sample_control(&f->prm, &f->rng, f->v_mps, f->u1, &v, &s);
    lslam_motion_rates_t r;
    (void)lslam_motion_rates(&f->prm.vehicle, pt->pose[2], s, &r); /* range checked at init */
    const float slip = sqrtf(f->prm.slip_m2ps * dt);
    pt->pose[0] += dt * v * r.g[0] + dt * s * r.k[0] + slip * lslam_rng_normal(&f->rng);
    pt->pose[1] += dt * v * r.g[1] + dt * s * r.k[1] + slip * lslam_rng_normal(&f->rng);
    pt->pose[2] = wrap_pi(pt->pose[2] + (dt * v * r.w + dt * s * r.kw));
    (void)phi_given; /* aided: filter.c sets the given heading after the step */
}

static void fs1_observe(lslam_filter_t *f, lslam_particle_t *pt, float *logw, const lslam_obs_t *obs, uint16_t n)
{
    lslam_scratch_t *sc = &f->scratch;
    lslam_obs_place(f, pt->pose[2], pt->pose[0], pt->pose[1], n);
    const uint16_t nm = lslam_associate(f, pt, obs, n, (const float (*)[2])sc->wpt, lslam_lmekf_eval1, NULL);
    for (uint16_t i = 0; i < nm; i++) {
        const uint16_t k = sc->as.mlist[i];
        const float ll = lslam_lmekf_update(f, pt, k, sc->as.match[k]);
        if (isnan(ll)) {
            lslam_particle_fault(f, logw);
            return;
        }
        *logw += ll;
    }
    lslam_lmekf_unexplained(f, pt, logw, obs, n);
    lslam_lm_evidence(f, pt, NULL);
}

static void fs1_pos_cov(const lslam_filter_t *f, const lslam_particle_t *pt, float cov[3])
{
    (void)f;
    (void)pt;
    cov[0] = cov[1] = cov[2] = 0.0f; /* a sampled pose: the particle carries no covariance */
}

static uint16_t no_slots(const lslam_params_t *prm)
{
    (void)prm;
    return 0u;
}

const lslam_variant_t lslam_variant_fastslam1 = {
    .name = "fastslam1",
    .motion = fs1_motion,
    .observe = fs1_observe,
    .pos_cov = fs1_pos_cov,
    .slots = no_slots,
};
