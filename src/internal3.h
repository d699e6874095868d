/* Internal interfaces of the 6-DoF core (not installed), the planar core's layers in 3-D
 * (docs/architecture.md): model3.c (the vehicle and sensor models), motion3.c (a particle's motion
 * between scans), assoc3.c (the scan's observations placed, associated, and what becomes of the
 * unexplained ones: the landmark table), one file per filter kind behind lslam3_variant_t
 * (dense3.c: lslam and lslam-exact; fastslam3.c: FastSLAM 1.0 and 2.0), and filter3.c, the only
 * file that knows every variant (through the table). They stand on the planar core's machinery:
 * pf.c (the particle set), assoc.c (the association's bookkeeping), densekf.h and active.h (the
 * dense filter and its active set, written once for D = 2 and 3), ekf.h (the landmark EKF). */
#ifndef LSLAM_INTERNAL3_H
#define LSLAM_INTERNAL3_H

#include <math.h>

#include "assoc_core.h"
#include "densekf.h"
#include "lslam_assert.h"
#include "lslam/filter3.h"
#include "mat.h"
#include "pf.h"

#define DIM3 LSLAM3_DENSE_DIM
_Static_assert(LSLAM_DKF_PACKED(LSLAM3_DENSE_DIM) >= 36, "FastSLAM 2.0's 6 x 6 pose Gaussian lives in the dense array");

/* FastSLAM 2.0's pose Gaussian: the full 6 x 6 over [dp, dtheta] (R_true = R exp([dtheta]x)) at the
 * start of the dense array, row stride 6 */
#define SG(pt, i, j) ((pt)->P[(i) * 6 + (j)])

/* the dense state's size in use and the index of slot u */
static inline uint16_t lslam3_dim(const lslam3_particle_t *pt)
{
    return (uint16_t)(3u + 3u * pt->n_active);
}

static inline uint16_t lslam3_slot_index(uint16_t u)
{
    return (uint16_t)(3u + 3u * u);
}

/* the packed 3x3 block of the dense covariance at (a, a) */
static inline void lslam3_block(const float *P, uint16_t a, float out[6])
{
    for (int c = 0; c < 3; c++) {
        for (int d = c; d < 3; d++) {
            out[lslam_sym_index(3, c, d)] = LSLAM_DKF(P, DIM3, a + c, a + d);
        }
    }
}

/* the packed 3x3 block of the dense covariance at (a, a) set to in */
static inline void lslam3_block_set(float *P, uint16_t a, const float in[6])
{
    for (int c = 0; c < 3; c++) {
        for (int d = c; d < 3; d++) {
            LSLAM_DKF(P, DIM3, a + c, a + d) = in[lslam_sym_index(3, c, d)];
        }
    }
}

/* ---- variants: one table entry per filter kind (filter3.c picks the entry; nothing else
 * switches on the kind) ----------------------------------------------------------------- */
struct lslam3_variant {
    /* one particle over dt with the held control */
    void (*motion)(lslam3_filter_t *f, lslam3_particle_t *pt, float dt);
    /* one scan for one particle (the scan's points in f->pts): association, updates, new
     * landmarks, evidence; adds the scan's log-likelihood to *logw (or marks it faulted) */
    void (*observe)(lslam3_filter_t *f, lslam3_particle_t *pt, float *logw, uint16_t n);
    /* the check of the variant's own state after a scan (every exit of it): negative variances
     * (float rounding) set to 0 and counted in psd_repairs; -1 when a value is not finite */
    int (*check)(lslam3_filter_t *f, lslam3_particle_t *pt);
    /* the particle's position covariance (packed 3x3) */
    void (*pos_cov)(const lslam3_filter_t *f, const lslam3_particle_t *pt, float out[6]);
    /* set it (before the first scan: a global start's region); NULL where the position is
     * sampled (FastSLAM 1.0) */
    void (*pos_cov_set)(lslam3_particle_t *pt, const float in[6]);
    /* floats of x and of P that a copy of the particle takes */
    void (*copy_size)(const lslam3_particle_t *pt, size_t *nx, size_t *nP);
    /* the rotation became known (aiding): the variant's terms of the rotation's uncertainty
     * dropped beyond the proposal's deviation (NULL: none) */
    void (*rotation_given)(lslam3_particle_t *pt);
    /* landmark l's dense slot given up, the landmark marginalised out of the filter (its record
     * then unused; NULL where no landmark has a slot: FastSLAM) */
    void (*release)(lslam3_filter_t *f, lslam3_particle_t *pt, uint16_t l);
};

extern const lslam3_variant_t lslam3_variant_lslam;
extern const lslam3_variant_t lslam3_variant_lslam_exact;
extern const lslam3_variant_t lslam3_variant_fastslam1;
extern const lslam3_variant_t lslam3_variant_fastslam2;

/* ---- motion3.c: the motion of a particle between scans ----------------------------------- */
/* the held control as body velocity vb, its noise sv and the measured body rates wm */
void lslam3_controls(const lslam3_filter_t *f, float vb[3], float sv[3], float wm[3]);
/* R turned by the body rates w over dt with the vehicle's model */
void lslam3_turn(const lslam3_filter_t *f, float R[9], const float w[3], float dt);
/* the translation over dt from rotation R: the midpoint rotation Rm, the mean dp and its
 * covariance Q (packed) */
void lslam3_translation(const lslam3_filter_t *f, const float R[9], float dt, float Rm[9], float dp[3], float Q[6]);
/* a pose Gaussian over dt: the mean (pt->x, pt->R) with the measured controls and the covariance
 * S over [dp, dtheta] (full 6 x 6) through the motion's Jacobians and noise */
void lslam3_gauss_motion(lslam3_filter_t *f, lslam3_particle_t *pt, float dt, float S[6][6]);
/* the motion model's draw (eq. 33): the rates w drawn, the mean translation added to pt->x, its
 * covariance in Q (packed); the caller adds Q or a draw of it, then turns pt->R by w */
void lslam3_sampled_step(lslam3_filter_t *f, lslam3_particle_t *pt, float dt, float Q[6], float w[3]);
/* [a]x */
/* resampling's copy of particle src into dst (dst != src): the rotation, the variant's used part
 * of x and P (dst's larger or smaller set left behind unread), the landmark table, the rotation
 * proposal's deviation. O(n^2) dense, O(L) */
void lslam3_particle_copy(lslam3_filter_t *f, uint16_t dst, uint16_t src);

/* the kind's function table (kind checked by lslam3_params_check), as lslam3_init sets it (for a
 * restored checkpoint). O(1) */
const lslam3_variant_t *lslam3_variant_of(lslam_filter_kind_t kind);

void lslam3_skew(const float a[3], float K[9]);

/* ---- assoc3.c: the scan's association and the landmark table ----------------------------- */
/* the landmark with id, or n_lm (absent; always for LSLAM_ID_UNKNOWN). O(L) */
uint16_t lslam3_find(const lslam3_particle_t *pt, uint32_t id);
/* the scan's points in the world at the particle's rotation (eqs. 37, 39): f->z, f->Q; with
 * `proposal` the rotation deviation's derivative f->Jeta and its part of each S, f->Seta_z. O(m) */
void lslam3_place(lslam3_filter_t *f, const lslam3_particle_t *pt, uint16_t n, int proposal);
/* the points whose decision is new or ignored, again at the particle's rotation (after a draw
 * moved it) */
void lslam3_place_unexplained(lslam3_filter_t *f, const lslam3_particle_t *pt, uint16_t n);
/* evaluate observation k against landmark l: Mahalanobis^2 and log-likelihood; with `far` > 0 a
 * pair certainly beyond far may be cut unevaluated (returns 1 as for an invalid one); 0 = valid */
typedef int (*lslam3_eval_fn)(const lslam3_filter_t *f, const lslam3_particle_t *pt, uint16_t k, uint16_t l, float far,
                              float *d2, float *ll);
/* the scan's association for one particle (assoc.c): every landmark evaluated, or the one with
 * the observation's id; resolved over the scan; the rest decided new or ignored. Returns the
 * matches, listed in f->as.mlist by likelihood. O(m L) */
/* the 6-DoF dense filter's terms of the joint compatibility test (src/dense3.c; assoc_core.h
 * lslam_joint_t): the innovation of observation k against landmark l, and the covariance of two
 * pairs' innovations (3 x 3 row-major; a pair with itself: its S, noise included). O(1) */
void lslam3_dense_joint_innov(const lslam3_filter_t *f, const lslam3_particle_t *pt, uint16_t k, uint16_t l,
                              float y[3]);
void lslam3_dense_joint_cov(const lslam3_filter_t *f, const lslam3_particle_t *pt, uint16_t k1, uint16_t l1,
                            uint16_t k2, uint16_t l2, float C[9]);
uint16_t lslam3_associate(lslam3_filter_t *f, lslam3_particle_t *pt, uint16_t n, lslam3_eval_fn eval,
                          const lslam_joint_t *jc);
/* the variant's state of a new landmark l at m (world) from observation k: 0, or -1 when it has
 * no room for it */
typedef int (*lslam3_start_fn)(lslam3_filter_t *f, lslam3_particle_t *pt, uint16_t l, const float m[3], uint16_t k);
/* the observation k's noise in the variant's measurement space (packed), for p0 */
typedef void (*lslam3_noise_fn)(const lslam3_filter_t *f, uint16_t k, float Rn[6]);
/* the observations no landmark explained: each new or ignored one weighs p0 (the density at
 * new_chi2 in the variant's measurement space); each new one starts a landmark theta = p + z
 * (start(); the table full or no room: pool_full) with its id; then the scan's retirement
 * (lslam3_retire). O(m) */
void lslam3_unexplained(lslam3_filter_t *f, lslam3_particle_t *pt, float *logw, uint16_t n, lslam3_noise_fn noise,
                        lslam3_start_fn start);
/* 1 when landmark lm is confirmed: seen prm.promote_hits times (a tentative one's misses count
 * its scans) */
static inline int lslam3_lm_confirmed(const lslam3_filter_t *f, const lslam3_landmark_t *lm)
{
    return lm->hits >= f->prm.promote_hits;
}
/* landmark lm sighted (its scan already marked): one more sighting (saturating); its misses (a
 * tentative one's in view, a confirmed one's contradictions) start over; a tentative one reaching
 * promote_hits is confirmed (counted in promoted). The claim's and the revisit's. O(1) */
static inline void lslam3_lm_sighted(lslam3_filter_t *f, lslam3_landmark_t *lm)
{
    const int tentative = !lslam3_lm_confirmed(f, lm);
    if (lm->hits < 255u) {
        lm->hits++;
    }
    if (tentative && lslam3_lm_confirmed(f, lm)) {
        f->cnt.promoted++;
    }
    lm->misses = 0u; /* a tentative one's misses in view, a confirmed one's contradictions: since now */
}
/* landmark l deleted: its slot released (the variant's), the last record moved into its place
 * (every index of the last one's renamed: its slot's). O(D n) with a slot, else O(1) */
void lslam3_lm_remove(lslam3_filter_t *f, lslam3_particle_t *pt, uint16_t l);
/* the tentative landmarks' evidence (prm.promote_hits > 1): each one's scans counted, one not
 * confirmed within promote_scans deleted, and one expected in the view (delete_misses: its mean
 * inside view_range_m, view_az_rad, view_el_rad less view_margin_m, seen from the particle's
 * pose) and not seen in delete_misses of its scans in a row deleted (each counted in deleted).
 * After the scan's new landmarks and retirement. O(L) */
void lslam3_tentative(lslam3_filter_t *f, lslam3_particle_t *pt);
/* retirement (prm.retire_misses) of the scan's contradicted landmarks (the pairs lslam3_associate
 * recorded; the rule in assoc_core.h lslam_assoc_retire_tally), after the scan's new landmarks;
 * counted in retired. O(pairs) plus the deletions */
void lslam3_retire(lslam3_filter_t *f, lslam3_particle_t *pt);
/* ---- revisit3.c: the revisit registration (prm.revisit_min; docs/algorithm.md 10f) --------- */
/* after the scan's association (nm matches): the scan's matched young landmarks (started within
 * revisit_young_scans) against the old ones (unseen for revisit_old_scans) within
 * revisit_radius_m and the drift bound vote for the offset old - young; the offset with the most
 * observations agreeing (within revisit_tol_m) is taken when at least revisit_min and half the
 * young ones seen agree and no other offset (beyond twice the tolerance) comes within 2 of its
 * support. Then each agreeing observation is matched to its old landmark instead (the nearest to
 * the mean offset t, one not seen in this scan), the position (x[0..2]) and every young
 * landmark's mean move by t, a young record (slot none) gets the shift's variance r2 =
 * revisit_tol_m^2 / 3 on its diagonal, and the particle is weighed for the offset (log N(t; 0,
 * s2 I), s2 = max(|t|^2, tol^2) / 3). Returns 1 with *young_id (the first young id) and *r2 for
 * the variant to add the shift's variance to its pose state (either may be NULL); 0 when nothing was registered (a
 * refused consensus counted in revisit_refused). Matches re-pointed, none added. O(m L) +
 * O(V^2), V votes at most LSLAM3_REVISIT_VOTES. */
int lslam3_revisit(lslam3_filter_t *f, lslam3_particle_t *pt, float *logw, uint16_t nm, uint32_t *young_id, float *r2);
/* a frozen (or FastSLAM) landmark record at m with the robot-explained part Pdep and the
 * marginal Pdep + Q[k] */
void lslam3_record(lslam3_filter_t *f, lslam3_particle_t *pt, uint16_t l, const float m[3], const float Pdep[6],
                   uint16_t k);
/* the check of every landmark record not in the dense filter (as lslam3_variant_t.check) */
int lslam3_check_records(lslam3_filter_t *f, lslam3_particle_t *pt);

#endif /* LSLAM_INTERNAL3_H */
