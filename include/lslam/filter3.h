/**
 * @file filter3.h
 * @brief 6-DoF L-SLAM (paper section 4): each particle samples only the vehicle's rotation; given
 * the sampled rotation history, its position and the landmarks' are one linear Kalman filter.
 *
 * Four filters, named as the planar ones (lslam3_params_t.kind, lslam_filter_kind_t): the exact
 * L-SLAM `lslam-exact` (every landmark of a particle in its dense filter, up to LSLAM3_MAX_ACTIVE),
 * the bounded `lslam` (an active set in the dense filter, the rest frozen with their marginals and
 * re-entered by covariance intersection: bounded work per step whatever the map's size), and
 * FastSLAM 1.0 and 2.0 for comparison. Data association unknown (each particle matches its
 * observations to its landmarks by likelihood, resolved over the scan) or known (each observation
 * carries its landmark's id). It stands on the planar core's machinery - the particle weights and
 * resampling (pf.c), the association bookkeeping (assoc.c), the dense Kalman filter and its active
 * set (densekf.h, active.h: the same code as the planar `lslam`'s with D = 3), the landmark EKF
 * (ekf.h), the matrix module and the random generator - not on copies of it. docs/algorithm.md
 * section 10 gives the math.
 *
 * Motion (model3.h): the airplane-like vehicle of eq. 3 (controls: speed along body X, roll rate,
 * pitch rate) or a rigid body (body velocity and body rates); the rates are sampled per particle
 * (eq. 33), the translation is linear given the rotation at the start of each interval, with the
 * speed's noise as its covariance. Measurement: range, azimuth and elevation (eq. 5), turned
 * into the relative position z = theta - p = R z_body with the covariance R Q_body R^T (eq. 39).
 *
 * Use:
 *   lslam3_params_t prm; lslam3_params_default(&prm);
 *   static lslam3_filter_t f;
 *   lslam3_init(&f, &prm, p0, R0, seed);
 *   lslam3_control(&f, t_us, u);           // u: airplane {v, wx, wy}; rigid {vx, vy, vz, wx, wy, wz}
 *   lslam3_observe(&f, t_us, obs, n, &rep); // each scan (rep may be NULL)
 *   lslam3_estimate(&f, p, R);
 * Costs: lslam3_control O(P); lslam3_observe O(P m (K + n^2)) + resampling O(P n^2), n = 3 + 3 K.
 * Fixed memory, no allocation, I/O, clock or global state, as the planar filter.
 */
#ifndef LSLAM_FILTER3_H
#define LSLAM_FILTER3_H

#include <stddef.h>
#include <stdint.h>

#include "lslam/assoc.h"
#include "lslam/config.h"
#include "lslam/particles.h"
#include "lslam/rng.h"
#include "lslam/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The 6-DoF motion models (lslam3_params_t.motion). */
typedef enum {
    LSLAM3_MOTION_AIRPLANE = 0, /**< eq. 3: u = {v along body X, roll rate wx, pitch rate wy} */
    LSLAM3_MOTION_RIGID = 1     /**< u = {body velocity vx, vy, vz, body rates wx, wy, wz} */
} lslam3_motion_t;

/** Run-time parameters; lslam3_params_default() fills the paper's simulation values. */
typedef struct {
    uint16_t n_particles; /**< 1..LSLAM_MAX_PARTICLES */
    lslam_filter_kind_t kind; /**< the filter (types.h): lslam, lslam-exact, fastslam1, fastslam2 */
    uint32_t motion;      /**< lslam3_motion_t */
    float sigma_v_mps[3]; /**< velocity noise std: airplane [0] (speed), rigid body x, y, z */
    float sigma_w_rps[3]; /**< angular rate noise std, body x, y, z (the airplane uses x, y) */
    float sigma_range_m;
    float sigma_az_rad;
    float sigma_el_rad;
    uint8_t known_association; /**< 1: use lslam3_obs_t.id */
    float gate_chi2;           /**< accept a match when Mahalanobis^2 < gate_chi2 (3 dof) */
    float new_chi2;            /**< a new landmark when no landmark is within new_chi2 (>= gate);
                                    between the two, the observation is ignored. Both weigh their
                                    particle by the density at new_chi2 (p0) */
    float resample_ess_frac; /**< resample when ESS < frac * n_particles */
    float max_speed_mps;     /**< physical limits of the inputs (LSLAM_ERR_LIMIT beyond) */
    float max_rate_rps;
    float max_obs_range_m;
    float min_obs_range_m;   /**< an observation nearer than this (a range, a point's distance) is
                                  refused, LSLAM_ERR_LIMIT: no sensor measures it, and at ~0 its
                                  first-order covariance underflows (default 0.01 m) */
    float min_point_sigma_m; /**< a point observation whose covariance has an eigenvalue below
                                  this squared is refused, LSLAM_ERR_LIMIT: no sensor locates a
                                  point that well, and a landmark known that much better than the
                                  robot loses its variance to float rounding (default 1e-4 m) */
    uint32_t max_gap_ms; /**< an interval longer than this is integrated over max_gap_ms only */
    uint16_t max_updates; /**< matched observations a particle updates with per scan, the
                               likeliest first (the rest stay matched, unused; counted in capped):
                               0 (default) all; what bounds a scan's work in the dense filter */
    /* the bounded variant */
    uint16_t active_slots;  /**< landmarks in the dense filter at once: 1..LSLAM3_MAX_ACTIVE */
    uint16_t active_window; /**< a landmark unseen for this many scans is frozen; 0: none is by
                                 age, only the least recently seen when a slot is needed */
    float ci_w_min;         /**< the covariance-intersection weight's range, 0 < min <= max < 1 */
    float ci_w_max;
    uint8_t ci_split; /**< 1: only the robot-correlated part of a frozen landmark's covariance is
                           inflated on re-entry (split CI); 0: all of it (plain CI) */
    uint8_t rotation_proposal; /**< L-SLAM (both variants): 1 (default) draws each particle's
                                    rotation at a scan from a proposal that includes the scan (its
                                    deviation a Gaussian kept with the position's filter since the
                                    last scan); 0 draws the rates from the motion model (eq. 33,
                                    the paper's) */
    uint8_t sampled_association; /**< L-SLAM, unknown association: 1 (default) ranks each
                                      observation's candidates at a position drawn per particle
                                      from its filter (the landmarks conditioned on it), so that
                                      particles try different associations where the map is
                                      ambiguous; 0 ranks them at the mean (docs/algorithm.md 6) */
    uint8_t joint_compat;        /**< L-SLAM, unknown association: the joint compatibility
                                      search (JCBB; docs/algorithm.md 7a) chooses the scan's
                                      pairings - 0 off (default), 1 where the scan is ambiguous,
                                      2 at every scan */
    uint8_t localise;            /**< 1: no new landmarks - localisation on the map the particles
                                      have (lslam3_map_load); an observation no landmark explains
                                      weighs as a new one would and is counted in unmapped */
    uint8_t retire_misses;       /**< a landmark contradicted in this many scans since its last
                                      sighting is deleted (0 = never, the default): contradicted
                                      when a point within retire_chi2 of it went to another
                                      landmark or started one, and no point within retire_chi2
                                      was ignored (docs/algorithm.md 7, the planar filters' rule).
                                      Off while localising */
    float retire_chi2;           /**< Mahalanobis^2 (3 dof) of a point to a landmark that counts
                                      as near it for retirement (default 30) */
    uint8_t band_new_scans;      /**< the band's new landmarks, the planar filters' rule: a point
                                      in the ignore band of its nearest landmark (beyond
                                      gate_chi2, within new_chi2) starts a landmark when that one
                                      was seen within the last band_new_scans scans and lies at
                                      least band_new_sep_m from it; 0 = off (default), 1..255 */
    float band_new_sep_m;        /**< with band_new_scans: the least distance in metres (default
                                      0.5, >= 0) */
    uint8_t promote_hits;        /**< sightings that confirm a tentative landmark (1 = every new
                                      landmark confirmed at once, the default): a tentative one
                                      takes part in the association and the updates, is never
                                      retired nor an old landmark of the revisit registration,
                                      and is deleted when not confirmed within promote_scans
                                      (docs/algorithm.md 7, the planar filters' window) */
    uint8_t promote_scans;       /**< a tentative landmark not confirmed within this many scans
                                      of its first sighting is deleted (0 = never; default 40) */
    uint8_t delete_misses;       /**< a tentative landmark expected in the sensor's view (its mean
                                      inside the view below, by the particle's own pose) and not
                                      seen in this many of its scans in a row is deleted (0 = never,
                                      the default; needs view_range_m). The planar filters' rule */
    float view_range_m;          /**< the sensor's view for that evidence: its range (0 = not
                                      known, the default) ... */
    float view_az_rad;           /**< ... its full width in azimuth, (0, 2 pi]
                                      (default 2 pi) ... */
    float view_el_rad;           /**< ... and in elevation, (0, pi] (default pi) ... */
    float view_yaw_rad;          /**< ... about its centre direction in the body frame: yaw about
                                      body Z from body X, [-pi, pi] (default 0; pi: a sensor
                                      looking backwards) ... */
    float view_pitch_rad;        /**< ... then pitch towards body +Z (the elevation's sign),
                                      [-pi/2, pi/2] (default 0) */
    float view_margin_m;         /**< a landmark nearer than this to the view's edge (or to the
                                      sensor) is not expected (default 0.3) */
    float p_detect;              /**< the misses in the weights, as the planar filters': a confirmed
                                      landmark expected in the view weighs log(p_detect) when
                                      matched and log(1 - p_detect) when missed; 0 (default) off,
                                      [0, 1); needs view_range_m */
    float p_redetect;            /**< with p_detect, as the planar filters': a miss of a landmark
                                      not seen at the previous scan weighs log(1 - p_redetect); 0
                                      (default): p_detect, [0, 1) */
    /* L-SLAM, unknown association: the revisit registration (docs/algorithm.md 10f). A return to
     * mapped ground with an offset the particle's covariance does not hold starts young copies
     * of the old landmarks; their pattern is registered against the old map: each young
     * landmark seen in the scan and each old one within revisit_radius_m vote for the offset
     * between them, and a consensus re-points the young ones' matches to their old partners,
     * with the offset's size as a common variance of the position and the young landmarks */
    uint8_t revisit_min;         /**< the consensus: at least this many young landmarks agree
                                      within revisit_tol_m (and half of those seen, and 2 more
                                      than any other offset); 0 (default) off */
    float revisit_radius_m;      /**< the largest offset searched (default 5) */
    float revisit_tol_m;         /**< votes within this of each other agree (default 0.4) */
    uint16_t revisit_old_scans;  /**< old: unseen for this many scans (default 80) */
    uint16_t revisit_young_scans; /**< young: started within this many scans (default 150;
                                       below LSLAM3_REVISIT_RING) */
    float revisit_drift;         /**< an offset is at most this per metre travelled since the old
                                      landmark's last sighting, plus revisit_tol_m (default 0.05) */
} lslam3_params_t;

/** One observation: range, azimuth (from body X towards Y), elevation (towards Z) and the
 *  landmark's id (known association; LSLAM_ID_UNKNOWN otherwise). */
typedef struct {
    float range_m;
    float az_rad;
    float el_rad;
    uint32_t id;
} lslam3_obs_t;

/** One point observation: the landmark's position in the body frame with its covariance
 *  {xx, xy, xz, yy, yz, zz} (a stereo camera's triangulation, a depth sensor), and its id. */
typedef struct {
    float z[3];
    float Q[6];
    uint32_t id;
} lslam3_point_t;

/** Event counters since lslam3_init(). */
typedef struct {
    uint32_t controls;        /**< accepted control samples */
    uint32_t scans;           /**< accepted scans */
    uint32_t updates;         /**< Kalman updates (matched observations, over the particles) */
    uint32_t ignored;         /**< observations in the ignore band (over the particles) */
    uint32_t conflicts;       /**< observations that lost their landmark to a likelier one */
    uint32_t joint_runs;      /**< joint compatibility searches run (a particle's scan each) */
    uint32_t joint_unpaired;  /**< observations with candidates the joint search left unmatched */
    uint32_t joint_cut;       /**< joint searches cut short by LSLAM_JOINT_BUDGET */
    uint32_t new_landmarks;   /**< landmarks started (over the particles) */
    uint32_t pool_full;       /**< observations of a new landmark with no room for it (over the particles) */
    uint32_t frozen;          /**< landmarks frozen (bounded variant) */
    uint32_t reentered;       /**< frozen landmarks re-entered by covariance intersection */
    uint32_t dense_full;      /**< matched frozen landmarks left out: every slot seen in the scan */
    uint32_t resamples;       /**< resampling steps */
    uint32_t numeric_faults;  /**< particles whose update failed (weight 0 until resampled) */
    uint32_t weight_resets;   /**< scans where every particle had zero weight (weights reset) */
    uint32_t psd_repairs;     /**< negative variances (float rounding) set to 0 after a scan */
    uint32_t rejected_inputs; /**< calls refused: NUMERIC, LIMIT, TIME */
    uint32_t time_gaps;       /**< intervals longer than max_gap_ms */
    uint32_t eta_first;       /**< particle scans whose rotation deviation was drawn before the
                                   dense update (the cheaper order there) */
    uint32_t capped;          /**< matched observations left out of the updates by max_updates */
    uint32_t unmapped;        /**< observations no landmark explained, not started (localise) */
    uint32_t matched;         /**< observations matched to a landmark (over the particles; as the
                                   planar counter: matched = updates + capped + the re-entries
                                   that found no slot) */
    uint32_t retired;         /**< landmarks deleted as contradicted (retire_misses) */
    uint32_t promoted;        /**< tentative landmarks confirmed (promote_hits) */
    uint32_t deleted;         /**< tentative landmarks deleted: not confirmed in promote_scans, or
                                   missed in view delete_misses times in a row */
    uint32_t revisits;        /**< particle scans whose young landmarks were registered to old ones */
    uint32_t revisit_refused; /**< particle scans with a consensus refused as ambiguous */
    uint32_t band_started;    /**< band points started as landmarks (band_new_scans; among
                                   new_landmarks, not among ignored) */
} lslam3_counters_t;

/** A landmark of a particle (private). In the dense filter (slot != LSLAM_NONE) its mean and
 *  covariance are there; frozen, they are here. */
typedef struct {
    float m[3];         /**< frozen: mean */
    float P[6];         /**< frozen: marginal covariance {xx, xy, xz, yy, yz, zz} */
    float Pdep[6];      /**< frozen: its part explained by the robot's position when frozen */
    uint32_t id;        /**< its id (LSLAM_ID_UNKNOWN: none, under known association) */
    uint32_t last_seen; /**< scan of the last sighting */
    uint16_t slot;      /**< dense slot, LSLAM_NONE when frozen */
    uint8_t hits;       /**< sightings (saturating) */
    uint8_t misses;     /**< confirmed (hits >= promote_hits): scans contradicted since the last
                             sighting (retire_misses); tentative: scans in view since the last
                             one (delete_misses) - the planar record's */
    uint8_t age;        /**< tentative: scans since its first sighting (promote_scans; saturating) */
    uint8_t pad_[3];    /**< 0 (every byte of a record set: copies, checkpoints) */
} lslam3_landmark_t;

/** A particle (private: read it through the accessors). */
typedef struct {
    float R[9];                                   /**< sampled rotation, body to world */
    float x[LSLAM3_DENSE_DIM];                    /**< [p, theta of slot 0, slot 1, ...] */
    float P[LSLAM_DKF_PACKED(LSLAM3_DENSE_DIM)]; /**< L-SLAM: packed upper triangle; FastSLAM 2.0: 6 x 6 */
    uint16_t slot_lm[LSLAM3_MAX_ACTIVE];          /**< the landmark in each slot */
    lslam3_landmark_t lm[LSLAM3_MAX_LANDMARKS];   /**< every landmark, in the order started */
    float Seta[6];                                /**< rotation proposal: the deviation's covariance */
    float Cpe[9];                                 /**< rotation proposal: Cov(p, deviation), row-major */
    uint16_t n_active;                            /**< slots in use */
    uint16_t n_lm;                                /**< landmarks */
} lslam3_particle_t;

struct lslam3_variant; /* the filter kind's function table (src/internal3.h) */
typedef struct lslam3_variant lslam3_variant_t;

/** The whole 6-DoF filter (private fields: write it only through init / control / observe). */
typedef struct {
    lslam3_params_t prm;
    const lslam3_variant_t *variant; /* the kind's functions (set by lslam3_init) */
    lslam_rng_t rng;
    int64_t t_us;
    float u[6]; /**< held control */
    uint8_t have_control;
    uint8_t initialised;
    uint32_t scan;    /**< scans processed */
    uint32_t next_id; /**< next landmark id under unknown association */
    float odo_m;      /**< distance travelled by the held controls (the revisit's drift bound) */
    uint32_t rv_id[LSLAM3_REVISIT_RING]; /**< the revisit's history: scan s's first new id at s % ring, */
    float rv_odo[LSLAM3_REVISIT_RING];   /**< and odo_m then */
    lslam_pf_t pf;
    lslam3_counters_t cnt;
    uint16_t n_last_obs; /**< observations of the last scan call */
    uint32_t obs_lm[LSLAM_MAX_PARTICLES][LSLAM3_MAX_OBS]; /**< that call: the id of the landmark particle
                                               i's history matched or started with observation k, or
                                               LSLAM_ID_UNKNOWN (lslam3_obs_landmark) */
    lslam_assoc_t as; /* scratch: one particle's association of a scan */
    lslam3_point_t pts[LSLAM3_MAX_OBS];  /* scratch: a scan's observations as body-frame points */
    lslam3_obs_t sph[LSLAM3_MAX_OBS];    /* scratch: the scan as measured, when spherical */
    uint8_t scan_sph;                    /* scratch: 1 when the scan is spherical */
    float z[LSLAM3_MAX_OBS][3];          /* scratch: world-frame relative positions of a scan */
    float Jeta[LSLAM3_MAX_OBS][9];       /* scratch: d z / d deviation ([z]x R), rotation proposal */
    float Seta_z[LSLAM3_MAX_OBS][6];     /* scratch: the deviation's part of each innovation's S */
    float Q[LSLAM3_MAX_OBS][6];          /* scratch: their covariances */
    float M[(LSLAM_DKF_PASS_ROWS + 3) * LSLAM3_DENSE_DIM]; /* scratch: the dense update's workspaces */
    float G[(LSLAM_DKF_PASS_ROWS + 3) * LSLAM3_DENSE_DIM];
    float W[LSLAM_PROPOSAL_STACK * LSLAM_PROPOSAL_STACK]; /* scratch: the rotation proposal's stacked innovation */
    uint16_t ua[LSLAM3_MAX_OBS];         /* scratch: rotation proposal, each match's block in the dense state */
    float uz[3 * LSLAM3_MAX_OBS];        /* scratch: its relative position */
    float uQ[6 * LSLAM3_MAX_OBS];        /* scratch: its noise */
    float uJ[9 * LSLAM3_MAX_OBS];        /* scratch: its derivative by the deviation */
    uint16_t id_hint[LSLAM3_MAX_OBS]; /* scratch: known association, where the last particle had each id */
    lslam_assoc_draw_t adraw; /* scratch: sampled association, the particle's drawn position */
    struct {
        uint16_t k, l; /* the scan's observation of a young landmark, an old one */
        float d[3];    /* the offset old - young */
    } rv[LSLAM3_REVISIT_VOTES]; /* scratch: the revisit's votes */
    lslam3_particle_t particle[LSLAM_MAX_PARTICLES];
} lslam3_filter_t;

/** The paper's 3-D simulation values (section 5.2): airplane, sigma_v 0.05 m/s, sigma_w 1 deg/s,
 *  sigma_range 0.1 m, sigma_angles 3 deg; 20 particles; the bounded variant with 30 active slots
 *  (at most LSLAM3_MAX_ACTIVE), no freezing by age, split CI over [0.05, 0.95], the rotation
 *  proposal. O(1). */
void lslam3_params_default(lslam3_params_t *prm);

/** Check a parameter set as lslam3_init() does; `why` (may be NULL) names the first parameter
 *  refused, its value and its allowed range (as lslam_params_check()). Pure, O(1).
 *  @return LSLAM_OK, LSLAM_ERR_CONFIG (refused), LSLAM_ERR_ARG (prm NULL). */
lslam_status_t lslam3_params_check(const lslam3_params_t *prm, lslam_param_error_t *why);

/** Check the parameters and reset the filter to the known pose (p0, R0; R0 a rotation up to
 *  rounding - every entry of R0^T R0 - I within 0.05, det > 0 - re-orthonormalised).
 *  O(P). @return LSLAM_OK; LSLAM_ERR_ARG (NULL); LSLAM_ERR_NUMERIC (a non-finite pose, an R0 that is
 *  no rotation);
 *  LSLAM_ERR_CONFIG (a parameter out of range: lslam3_params_check() says which); LSLAM_ERR_BUILD (compiled with other capacities
 *  than the library: a macro, as lslam_init(); *f untouched); on error nothing changed. */
#define lslam3_init(f, prm, p0, R0, seed) \
    lslam3_init_build((f), (prm), (p0), (R0), (seed), LSLAM_BUILD_KEY, sizeof(lslam3_filter_t))
LSLAM_NODISCARD lslam_status_t lslam3_init_build(lslam3_filter_t *f, const lslam3_params_t *prm, const float p0[3], const float R0[9],
                                 uint64_t seed, uint32_t build_key, size_t filter_bytes);

/** A control sample at t_us: the motion since the previous event is integrated with the held
 *  control (zero-order hold), then u is held. O(P).
 *  @return LSLAM_OK; LSLAM_ERR_ARG; LSLAM_ERR_STATE; LSLAM_ERR_NUMERIC (a value not finite);
 *  LSLAM_ERR_LIMIT (a speed beyond max_speed_mps, a rate beyond max_rate_rps); LSLAM_ERR_TIME (t_us
 *  before the filter's time). On error nothing changed; NUMERIC, LIMIT and TIME count in
 *  rejected_inputs. */
LSLAM_NODISCARD lslam_status_t lslam3_control(lslam3_filter_t *f, int64_t t_us, const float u[6]);

/** As lslam3_control(), but every particle's rotation at t_us becomes R_given (rotation aiding,
 *  and the oracle tests: given the rotation history the filter is the exact linear one).
 *  @return as lslam3_control(); LSLAM_ERR_NUMERIC also for an R_given that is no rotation (as
 *  lslam3_init's R0). */
LSLAM_NODISCARD lslam_status_t lslam3_control_aided(lslam3_filter_t *f, int64_t t_us, const float u[6], const float R_given[9]);

/** A scan of n observations at t_us (motion integrated first). Each particle associates them with
 *  its landmarks (the likeliest within gate_chi2, no landmark taken twice; or by id), updates the
 *  matched ones in order of likelihood, and starts a landmark from each observation with no
 *  landmark within new_chi2 (weight p0) while its dense filter has room, else counts it in
 *  pool_full. Then the weights are normalised
 *  and the particles resampled when the effective sample size is low. O(P m n^2).
 *  @return LSLAM_OK; LSLAM_ERR_ARG; LSLAM_ERR_STATE; LSLAM_ERR_CAPACITY (n > LSLAM3_MAX_OBS);
 *  LSLAM_ERR_NUMERIC (a non-finite value, range <= 0, an angle outside its
 *  domain: |azimuth| beyond 2 pi, |elevation| beyond pi/2, each by more than 5 sigma of its noise); LSLAM_ERR_LIMIT (range beyond
 *  max_obs_range_m or below min_obs_range_m); LSLAM_ERR_TIME. On error nothing changed; all but ARG and STATE count in
 *  rejected_inputs. `rep` (may be NULL): what the step did, as lslam_observe()'s (the
 *  LSLAM_STEP_* fault bits of the counters that grew in it; no out-of-range bit: the 6-DoF filter
 *  refuses what is beyond its reach). */
LSLAM_NODISCARD lslam_status_t lslam3_observe(lslam3_filter_t *f, int64_t t_us, const lslam3_obs_t *obs, uint16_t n,
                                              lslam_step_report_t *rep);

/** As lslam3_observe(), with point observations in the body frame (z, Q) instead of range,
 *  azimuth and elevation. O(P m (K + n^2)).
 *  @return as lslam3_observe(); LSLAM_ERR_NUMERIC also for a covariance that is not positive
 *  definite; LSLAM_ERR_LIMIT for a point beyond max_obs_range_m, nearer than min_obs_range_m, with a
 *  covariance below min_point_sigma_m^2 I (its least eigenvalue), or with a variance beyond
 *  max_obs_range_m^2 (a point located no better than the sensor's reach). */
LSLAM_NODISCARD lslam_status_t lslam3_observe_points(lslam3_filter_t *f, int64_t t_us, const lslam3_point_t *pts,
                                                     uint16_t n, lslam_step_report_t *rep);

/** A global start, as lslam_spread(): after lslam3_init and before the first scan, every
 *  particle's position drawn uniformly over the box [lo, hi] (lo[0..2], hi[0..2]: x, y, z [m])
 *  and its rotation the start's turned about the world's vertical (z) by an angle drawn over
 *  [lo[3], hi[3]] [rad] - 2 pi or more: the whole heading circle; the pitch and roll stay the
 *  start's (the gravity an IMU sees gives them). The weights stay equal. O(P).
 *  @return LSLAM_OK; LSLAM_ERR_ARG (NULL); LSLAM_ERR_STATE (not initialised, or a scan already);
 *  LSLAM_ERR_NUMERIC (a bound not finite, lo above hi). */
LSLAM_NODISCARD lslam_status_t lslam3_spread(lslam3_filter_t *f, const float lo[4], const float hi[4]);

/** Weighted mean position and the weighted chordal mean of the rotations (the rotation nearest
 *  sum w R, its polar factor; the heaviest particle's when the rotations spread so far that the
 *  sum has det <= 0); either output may be NULL. O(P).
 *  @return LSLAM_OK, LSLAM_ERR_ARG, LSLAM_ERR_STATE. */
lslam_status_t lslam3_estimate(const lslam3_filter_t *f, float p[3], float R[9]);

/** The covariance {xx, xy, xz, yy, yz, zz} of the position about the weighted mean
 *  (lslam3_estimate): the mixture sum w_i (P_i + d_i d_i^T) / sum w_i of the particles' position
 *  covariances and spread - the estimate's uncertainty a user fuses downstream. O(P).
 *  @return LSLAM_OK; LSLAM_ERR_ARG (NULL); LSLAM_ERR_STATE (not initialised); LSLAM_ERR_NUMERIC
 *  (no particle of finite weight). */
lslam_status_t lslam3_position_cov(const lslam3_filter_t *f, float P[6]);

/** Landmark `i` of particle `particle`: mean, covariance {xx, xy, xz, yy, yz, zz} and id (any
 *  output may be NULL). O(1). @return LSLAM_OK, LSLAM_ERR_ARG (a bad index, not initialised). */
lslam_status_t lslam3_landmark_get(const lslam3_filter_t *f, uint16_t particle, uint16_t i, float m[3], float P[6],
                               uint32_t *id);

/** Landmarks of a particle, in its dense filter and frozen (0 for a bad index). O(1). */
uint16_t lslam3_landmark_count(const lslam3_filter_t *f, uint16_t particle);

/** Landmarks in a particle's dense filter (0 for a bad index). O(1). */
uint16_t lslam3_active_count(const lslam3_filter_t *f, uint16_t particle);

/** Position mean and covariance {xx, xy, xz, yy, yz, zz} of one particle, and its rotation (any
 *  output may be NULL). O(1). @return LSLAM_OK, LSLAM_ERR_ARG. */
lslam_status_t lslam3_particle_pose(const lslam3_filter_t *f, uint16_t particle, float p[3], float P[6], float R[9]);

/** The log weight of a particle relative to the heaviest, after the last step. O(1). */
float lslam3_log_weight(const lslam3_filter_t *f, uint16_t particle);

/** The particle whose state particle i holds after the last scan call's resampling was that
 *  index before it (i itself when nothing was resampled; 0xFFFF for a bad index), as the planar
 *  lslam_particle_parent(). O(1). */
uint16_t lslam3_particle_parent(const lslam3_filter_t *f, uint16_t particle);

/** The heaviest particle (the first of equals; 0 before init), as lslam_best_particle(). O(P). */
uint16_t lslam3_best_particle(const lslam3_filter_t *f);

/** The last scan call's association, as the planar filter's lslam_obs_landmark(): the id of the
 *  landmark that particle i's history matched or started with observation k of that call;
 *  LSLAM_ID_UNKNOWN when the observation was ignored, lost a conflict, found no room or no slot
 *  (and for a bad index or an uninitialised filter). Resampling carries it with the particle.
 *  O(1). */
uint32_t lslam3_obs_landmark(const lslam3_filter_t *f, uint16_t particle, uint16_t k);

/** The event counters (NULL for f NULL). O(1). */
const lslam3_counters_t *lslam3_counters(const lslam3_filter_t *f);

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_FILTER3_H */
