/* Internal interfaces of the lslam core (not installed). */
#ifndef LSLAM_INTERNAL_H
#define LSLAM_INTERNAL_H

#include <math.h>

#include "lslam/filter.h"

#ifndef LSLAM_ASSERT
/* Internal invariants; override with -DLSLAM_ASSERT(x)=... (e.g. a firmware fault handler). */
#define LSLAM_ASSERT(x) ((void)0)
#endif

#define LSLAM_PI 3.14159265358979f
#define LSLAM_LOG_2PI 1.83787706641f

/* association decisions */
enum { DEC_NONE = 0, DEC_MATCH = 1, DEC_NEW = 2, DEC_IGNORE = 3, DEC_FAR = 4 };

/* symmetric 2x2 {a, b, c} = [[a, b], [b, c]] helpers */
static inline float sym2_det(const float S[3])
{
    return S[0] * S[2] - S[1] * S[1];
}
/* inverse; returns the determinant (<= 0 or NaN: not positive definite, Si set to 0) */
static inline float sym2_inv(const float S[3], float Si[3])
{
    const float d = sym2_det(S);
    if (d > 0.0f && S[0] > 0.0f) {
        const float id = 1.0f / d;
        Si[0] = S[2] * id;
        Si[1] = -S[1] * id;
        Si[2] = S[0] * id;
        return d;
    }
    Si[0] = Si[1] = Si[2] = 0.0f;
    return d > 0.0f ? -d : d; /* S[0] <= 0 with det > 0 is negative definite */
}
static inline float sym2_quad(const float Si[3], float y0, float y1)
{
    return Si[0] * y0 * y0 + 2.0f * Si[1] * y0 * y1 + Si[2] * y1 * y1;
}
/* log N(y; 0, S) from d2 and det S */
static inline float gauss_ll(float d2, float detS)
{
    return -0.5f * d2 - LSLAM_LOG_2PI - 0.5f * logf(detS);
}

/* ---- map.c: landmark pool, spatial grid, tentative list ------------------------------- */
void lslam_grid_reset(lslam_particle_t *pt);
void lslam_grid_insert(const lslam_filter_t *f, lslam_particle_t *pt, uint16_t l, float x, float y);
void lslam_grid_remove(lslam_particle_t *pt, uint16_t l);
/* re-file landmark l if its position (x, y) moved to another cell */
void lslam_grid_move(const lslam_filter_t *f, lslam_particle_t *pt, uint16_t l, float x, float y);
/* mean of landmark l (dense slot or record) */
void lslam_lm_pos(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t l, float out[2]);
/* new landmark record at (x, y); LSLAM_NONE when the pool (or the tentative list) is full */
uint16_t lslam_lm_add(lslam_filter_t *f, lslam_particle_t *pt, float x, float y, uint32_t id);
/* delete landmark l (its dense slot must already be released); swap-remove with fix-ups */
void lslam_lm_remove(lslam_filter_t *f, lslam_particle_t *pt, uint16_t l);
/* mark a sighting of l at this scan (hits, last_seen) */
void lslam_lm_seen(lslam_filter_t *f, lslam_particle_t *pt, uint16_t l);
/* negative evidence for tentative landmarks, promotion; release_slot releases a dense slot */
typedef void (*lslam_release_fn)(lslam_filter_t *f, lslam_particle_t *pt, uint16_t l);
void lslam_lm_evidence(lslam_filter_t *f, lslam_particle_t *pt, lslam_release_fn release);

/* ---- assoc.c ------------------------------------------------------------------------- */
/* evaluate observation k against landmark l: Mahalanobis^2 and log-likelihood; 0 = valid */
typedef int (*lslam_eval_fn)(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k,
                             uint16_t l, float *d2, float *ll);
/* Fills scratch.match / decision for observations 0..n-1 whose decision is not DEC_FAR.
 * w[k] is the predicted world position of observation k. Matched landmarks are marked seen.
 * The matched observations are listed in scratch.order[0..return-1] by decreasing likelihood. */
uint16_t lslam_associate(lslam_filter_t *f, lslam_particle_t *pt, const lslam_obs_t *obs, uint16_t n,
                         const float (*w)[2], lslam_eval_fn eval);

/* ---- per-variant steps ----------------------------------------------------------------- */
void lslam_fs_motion(lslam_filter_t *f, lslam_particle_t *pt, float dt);
void lslam_fs2_motion(lslam_filter_t *f, lslam_particle_t *pt, float dt);
void lslam_dense_motion(lslam_filter_t *f, lslam_particle_t *pt, float dt, const float *phi_given);
void lslam_fs1_observe(lslam_filter_t *f, lslam_particle_t *pt, const lslam_obs_t *obs, uint16_t n);
void lslam_fs2_observe(lslam_filter_t *f, lslam_particle_t *pt, const lslam_obs_t *obs, uint16_t n);
void lslam_dense_observe(lslam_filter_t *f, lslam_particle_t *pt, const lslam_obs_t *obs, uint16_t n);
#if LSLAM_WITH_PAPER
void lslam_paper_motion(lslam_filter_t *f, lslam_particle_t *pt, float dt, const float *phi_given);
void lslam_paper_observe(lslam_filter_t *f, lslam_particle_t *pt, const lslam_obs_t *obs, uint16_t n);
#endif

/* sample the control of one particle: (v, s) + noise, steering clamped to the model's range */
void lslam_sample_control(lslam_filter_t *f, float *v, float *s);
/* L-SLAM motion of one particle over dt at heading phi: draws the particle's control
 * hypothesis, returns its heading increment, and gives the translation increment u and its noise
 * Q conditioned on that heading increment (linearised at the measured controls: the exact
 * Rao-Blackwell split of the control noise between the sampled and the Kalman part). */
float lslam_lslam_motion(lslam_filter_t *f, float phi, float dt, const float *dphi_given, float u[2],
                         float Q[3]);
/* log of the new-landmark factor for an observation with measurement-space covariance det */
float lslam_log_p0(const lslam_filter_t *f, float det_meas);
/* copy the used part of particle src to dst (no aliasing: every buffer is inside the particle) */
void lslam_particle_copy(const lslam_filter_t *f, lslam_particle_t *dst, const lslam_particle_t *src);
/* mark a particle dead after a numeric fault */
void lslam_particle_fault(lslam_filter_t *f, lslam_particle_t *pt);

#endif
