/* Internal interfaces of the planar core (not installed). The layers, bottom up
 * (docs/architecture.md): mat.h (small matrices), pf.c (particle machinery), car.c +
 * rangebearing.c (models), map.c (landmark pool and its grid), assoc.c (data association), one
 * file per filter variant behind lslam_variant_t, and filter.c, the only file that knows every
 * variant (through the table). Nothing below filter.c calls into it. */
#ifndef LSLAM_INTERNAL_H
#define LSLAM_INTERNAL_H

#include <math.h>

#include "assoc_core.h"
#include "lslam_assert.h"
#include "lslam/filter.h"
#include "mat.h"
#include "motion.h"
#include "pf.h"


/* association decisions (assoc_core.h) */
#define DEC_NONE LSLAM_DEC_NONE
#define DEC_MATCH LSLAM_DEC_MATCH
#define DEC_NEW LSLAM_DEC_NEW
#define DEC_IGNORE LSLAM_DEC_IGNORE
#define DEC_FAR LSLAM_DEC_FAR

/* ---- variants: one table entry per filter kind (filter.c picks the entry; nothing else
 * switches on the kind) ----------------------------------------------------------------- */
struct lslam_variant {
    const char *name; /* command-line name */
    /* motion of one particle over dt with the held control; phi_given: the heading at the end
     * of the interval is given (aiding), not sampled */
    void (*motion)(lslam_filter_t *f, lslam_particle_t *pt, float dt, const float *phi_given);
    /* one scan for one particle: association, updates, new landmarks, evidence; adds the
     * scan's log-likelihood to *logw (or marks it faulted). A faulted particle still leaves
     * pos_cov a covariance and its motion state consistent: when every particle faults, the
     * weight reset carries them on */
    void (*observe)(lslam_filter_t *f, lslam_particle_t *pt, float *logw, const lslam_obs_t *obs, uint16_t n);
    /* whether the variant's motion between scans is the pose Gaussian of the measured controls
     * (the heading proposal's [p, eta], FastSLAM 2.0's pose), pre-integrated once for every
     * particle (lslam_interval_t) and applied at the next scan; NULL or 0: `motion` moves every
     * particle at every motion step */
    int (*pre_integrates)(const lslam_params_t *prm);
    /* that Gaussian of one particle: its pose, P {xx, xy, yy} of the position and h {var of the
     * heading's deviation, its covariances with x and y}; read and written back */
    void (*gauss_get)(const lslam_filter_t *f, const lslam_particle_t *pt, float pose[3], float P[3], float h[3]);
    void (*gauss_set)(lslam_filter_t *f, lslam_particle_t *pt, const float pose[3], const float P[3], const float h[3]);
    /* the particle's own position covariance {xx, xy, yy} */
    void (*pos_cov)(const lslam_filter_t *f, const lslam_particle_t *pt, float cov[3]);
    /* dense slots the variant uses for the given parameters (0: no dense filter) */
    uint16_t (*slots)(const lslam_params_t *prm);
    /* copy of variant-only particle state on resampling (NULL: none) */
    void (*copy_extra)(lslam_particle_t *dst, const lslam_particle_t *src);
    /* landmark record `from` was removed (to == LSLAM_NONE) or moved to index `to` by a
     * swap-remove: fix the variant's references to it (NULL: none) */
    void (*lm_renamed)(lslam_particle_t *pt, uint16_t from, uint16_t to);
};

/* filter.c: the pre-integrated odometry (lslam_filter_t.ival) applied to every particle now;
 * lslam_observe does it before a scan, the accessors on copies. For code that reads the particles
 * themselves between scans (white-box tests). */
void lslam_flush_motion(lslam_filter_t *f);

/* resampling's copy of particle src into dst (dst != src): the used part of its state, whatever
 * either holds beyond it, and its record of the last scan's observations. O(n^2) dense, O(L) */
void lslam_particle_copy(lslam_filter_t *f, uint16_t dst, uint16_t src);

/* the kind's function table (kind checked by lslam_params_check): what lslam_init sets, for a
 * state restored from a checkpoint (checkpoint.c). O(1) */
const lslam_variant_t *lslam_variant_of(lslam_filter_kind_t kind);

extern const lslam_variant_t lslam_variant_lslam;
extern const lslam_variant_t lslam_variant_lslam_exact;
extern const lslam_variant_t lslam_variant_lslam_paper; /* motion == NULL when not built */
extern const lslam_variant_t lslam_variant_fastslam1;
extern const lslam_variant_t lslam_variant_fastslam2;

/* ---- map.c: landmark pool, spatial grid, tentative list ------------------------------- */
/* the grid cell of a coordinate (clamped to int16) and the bucket of a cell: the one hash */
static inline int16_t lslam_grid_cell(const lslam_filter_t *f, float v)
{
    float c = floorf(v * f->grid_inv_cell);
    if (!(c > -32767.0f)) { /* also catches NaN */
        c = -32767.0f;
    }
    if (c > 32767.0f) {
        c = 32767.0f;
    }
    return (int16_t)c;
}

static inline uint32_t lslam_grid_bucket(int16_t cx, int16_t cy)
{
    const uint32_t h = ((uint32_t)(uint16_t)cx * 73856093u) ^ ((uint32_t)(uint16_t)cy * 19349663u);
    return (h ^ (h >> 13)) & (LSLAM_GRID_BUCKETS - 1u);
}

void lslam_grid_reset(lslam_particle_t *pt);
void lslam_grid_insert(const lslam_filter_t *f, lslam_particle_t *pt, uint16_t l, float x, float y);
void lslam_grid_remove(lslam_particle_t *pt, uint16_t l);
/* re-file landmark l if its position (x, y) moved to another cell */
void lslam_grid_move(const lslam_filter_t *f, lslam_particle_t *pt, uint16_t l, float x, float y);
/* mean of landmark l (dense slot or record) */
void lslam_lm_pos(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t l, float out[2]);
/* new landmark record at (x, y); LSLAM_NONE when the pool (or the tentative list) is full */
uint16_t lslam_lm_add(lslam_filter_t *f, lslam_particle_t *pt, float x, float y, uint32_t id);
/* a landmark record at m with covariance P (NULL: zero; the variant fills it) and identity id,
 * tentative or confirmed, filed in the grid: LSLAM_NONE when the pool or the tentative list is
 * full (pool_full). lslam_lm_add's record, and a loaded map's (mapio.c). O(1) */
uint16_t lslam_lm_put(lslam_filter_t *f, lslam_particle_t *pt, const float m[2], const float P[3], uint32_t id,
                      int tentative);
/* delete landmark l (its dense slot must already be released); swap-remove with fix-ups */
void lslam_lm_remove(lslam_filter_t *f, lslam_particle_t *pt, uint16_t l);
/* 1 when world point q is inside the footprint (max_range_m, fov_rad) from pose {x, y, phi},
 * evidence_margin_m inside its edges: where a landmark is expected. O(1) */
int lslam_lm_in_view(const lslam_filter_t *f, const float pose[3], const float q[2]);
/* the misses in the weights (prm.p_detect > 0; docs/algorithm.md 6): the particle's confirmed
 * landmarks matched in this scan and those expected in view from its pose (lslam_lm_in_view;
 * the variant has set pt->pose to the scan's update) and not, weighed by
 * lslam_detection_loglik; 0 when off. Before the scan's new landmarks (lslam_unexplained). O(L) */
float lslam_lm_detection(const lslam_filter_t *f, const lslam_particle_t *pt);
/* count a sighting of l (hits, saturating; the claim marked last_seen) */
void lslam_lm_hit(lslam_particle_t *pt, uint16_t l);
/* negative evidence for tentative landmarks, promotion; release_slot releases a dense slot */
typedef void (*lslam_release_fn)(lslam_filter_t *f, lslam_particle_t *pt, uint16_t l);
/* the end of a particle's scan for its landmarks: the tentative ones confirmed, or deleted by
 * negative evidence or for want of confirmation within promote_scans */
void lslam_lm_evidence(lslam_filter_t *f, lslam_particle_t *pt, lslam_release_fn release);

/* ---- assoc_planar.c ------------------------------------------------------------------------- */
/* the scan's observations at heading phi: scratch.z (relative position, world axes), scratch.Q
 * (its covariance, paper eq. 18) and scratch.wpt (world point from position (px, py)). O(n) */
void lslam_obs_place(lslam_filter_t *f, float phi, float px, float py, uint16_t n);
/* scratch.wpt again from a new position (after the updates moved it). O(n) */
void lslam_obs_world(lslam_filter_t *f, float px, float py, uint16_t n);
/* evaluate observation k against landmark l: Mahalanobis^2 and log-likelihood; 0 = valid */
typedef int (*lslam_eval_fn)(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k,
                             uint16_t l, float *d2, float *ll);
/* Fills scratch.match / decision for observations 0..n-1 whose decision is not DEC_FAR.
 * w[k] is the predicted world position of observation k. Matched landmarks are marked seen.
 * The matched observations are listed in scratch.mlist[0..return-1] by decreasing likelihood. */
uint16_t lslam_associate(lslam_filter_t *f, lslam_particle_t *pt, const lslam_obs_t *obs, uint16_t n,
                         const float (*w)[2], lslam_eval_fn eval, const lslam_joint_t *jc);
/* the planar dense filter's terms of the joint compatibility test (src/dense.c; assoc_core.h
 * lslam_joint_t): the innovation of observation k against landmark l, and the covariance of two
 * pairs' innovations (2 x 2 row-major; a pair with itself: its S, noise included). O(1) */
void lslam_dense_joint_innov(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k, uint16_t l, float y[2]);
void lslam_dense_joint_cov(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k1, uint16_t l1, uint16_t k2,
                           uint16_t l2, float C[4]);
/* log of the new-landmark factor for an observation whose measurement-space covariance has
 * determinant det_meas */
float lslam_log_p0(const lslam_filter_t *f, float det_meas);
/* the observations no landmark explained: each in the ignore band weighs like a new landmark
 * (when prm.weigh_ignored); each DEC_NEW one starts a landmark at scratch.wpt[k] (start() sets
 * the variant's state of landmark l from observation k) and weighs p0. log_p0(f, k) gives the
 * factor in the variant's measurement space; first the misses in the weights (p_detect,
 * lslam_lm_detection) about pt->pose, which the variant has set to the scan's update (as the
 * evidence after it, lslam_lm_evidence, reads it). O(n), O(L) with p_detect */
typedef void (*lslam_start_fn)(lslam_filter_t *f, lslam_particle_t *pt, uint16_t k, uint16_t l);
typedef float (*lslam_p0_fn)(const lslam_filter_t *f, uint16_t k);
void lslam_unexplained(lslam_filter_t *f, lslam_particle_t *pt, float *logw, const lslam_obs_t *obs, uint16_t n,
                       lslam_p0_fn log_p0, lslam_start_fn start);

/* ---- shared by the variants ---------------------------------------------------------- */
/* mark a particle dead after a numeric fault */
static inline void lslam_particle_fault(lslam_filter_t *f, float *logw)
{
    lslam_pf_fault(logw, &f->cnt.numeric_faults);
}

#endif
