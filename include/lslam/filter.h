/**
 * @file filter.h
 * @brief The planar SLAM filter: L-SLAM (three variants) and FastSLAM 1.0 / 2.0 on one state.
 *
 * The whole filter is one caller-owned struct (lslam_filter_t) with fixed pools inside; the core
 * never allocates, never does I/O, never reads a clock and has no global state. Time is an input
 * (int64_t microseconds on every call). Random numbers come from a generator seeded by the caller
 * and kept in the struct, so a run is reproduced exactly from (parameters, seed, inputs).
 *
 * Use:
 *   lslam_params_t prm; lslam_params_default(&prm, LSLAM_FILTER_LSLAM);
 *   static lslam_filter_t f;                         // ~ sizeof: see lslam_filter_sizeof()
 *   lslam_init(&f, &prm, &start_pose, seed);
 *   lslam_control(&f, t_us, v_mps, u1);               // every odometry sample (zero-order hold):
 *                                                     // u1 steering [rad] or yaw rate [rad/s]
 *   lslam_observe(&f, t_us, obs, n_obs, &report);     // every scan
 *   lslam_estimate(&f, &pose, cov);                   // any time
 *
 * Costs (P particles, m observations, c candidates per observation, K active landmarks,
 * n = 2 + 2K, T tentative landmarks, u = the matched observations used, at most max_updates):
 *   lslam_control : O(1)  lslam / lslam-exact with the heading proposal, FastSLAM 2.0 (the
 *                         odometry is pre-integrated once for every particle and applied at the
 *                         next scan, O(P) there: docs/algorithm.md section 3c); O(P) otherwise
 *   lslam_observe : FastSLAM 1.0 / 2.0   O(P (m (q + c) + u))     + resampling
 *                   lslam / lslam-exact  O(P (m (q + c) + u n^2)) + resampling
 *                   lslam-paper          O(P (m (q + c) + u W))   + resampling (W smoothing window)
 *   resampling    : O(P (L + n^2)) copies of the used part of each particle map (L landmarks)
 *   (q: landmarks in the grid cells an observation's search touches, at most L.)
 * Worst case of one scan step of lslam, in instructions (x86-64, -O3; the constants are the mean
 * cost of each operation measured by callgrind on Victoria Park, K = 16: docs/RESULTS.md,
 * "Bounded work per step"):
 *   I <= P (44e3 + 1.2e3 m + u (6.7e3 + 10.1e3) (n / 34)^2 + 5.2e3 K + 4.4e3)
 *        (base; association and new landmarks per observation; each used match updated and
 *         re-entered; every active landmark frozen; the particle's resampling copy)
 * With m = LSLAM_MAX_OBS and u = max_updates (or m when 0) it depends on the capacities only;
 * max_updates is what bounds a scan with many observations.
 * None of them allocates; all scratch space is inside the struct.
 */
#ifndef LSLAM_FILTER_H
#define LSLAM_FILTER_H

#include <stddef.h>
#include <stdint.h>

#include "lslam/assoc.h"
#include "lslam/config.h"
#include "lslam/model.h"
#include "lslam/particles.h"
#include "lslam/rng.h"
#include "lslam/types.h"

#ifdef __cplusplus
extern "C" {
#endif


/** Run-time parameters. lslam_params_default() fills sound values; lslam_init() checks them. */
typedef struct {
    lslam_filter_kind_t kind;
    uint16_t n_particles; /**< 1..LSLAM_MAX_PARTICLES */
    lslam_vehicle_t vehicle; /**< the vehicle: motion model (car or rate) and geometry (model.h) */

    /* control noise (per odometry sample: the measured value is the true one plus white noise) */
    float sigma_v_mps;     /**< wheel speed noise, std */
    float sigma_steer_rad; /**< car: steering noise, std */
    float sigma_omega_rps; /**< rate model: yaw rate noise, std */
    float slip_m2ps;       /**< isotropic position noise floor (wheel slip), variance per second */

    /* sensor */
    float sigma_range_m;
    float sigma_bearing_rad;
    float max_range_m; /**< detections beyond are ignored; negative evidence uses it too */
    float fov_rad;     /**< full field of view centred ahead (for negative evidence), (0, 2 pi] */

    /* data association */
    uint8_t known_association; /**< 1: use lslam_obs_t.id (cost O(L) per observation) */
    float gate_chi2;           /**< accept a match when Mahalanobis^2 < gate_chi2 */
    float new_chi2;            /**< new landmark when no candidate is below new_chi2 (>= gate) */
    float search_radius_m;     /**< spatial query radius around the predicted landmark position */
    uint16_t max_updates;      /**< matched observations a particle updates with per scan, the
                                    likeliest first (0: all). The rest stay matched (their landmarks
                                    are seen, not duplicated) but do not update: the bound on a step's
                                    work. Counted in capped */
    uint8_t weigh_ignored;     /**< 1: an observation in the ignore band (or otherwise left unused)
                                    weighs its particle like a new landmark (p0), so a particle cannot
                                    gain weight by failing to explain observations */
    uint8_t localise;          /**< 1: no new landmarks - localisation on the map the particles
                                    have (a loaded one: lslam_map_load); an observation no landmark
                                    explains weighs as a new one would and is counted in unmapped */

    /* landmark management (real data) */
    uint8_t promote_hits;    /**< sightings that confirm a tentative landmark (1 = at once) */
    uint8_t delete_misses;   /**< unexplained misses in view that delete a tentative one (0 = never) */
    uint8_t promote_scans;   /**< a tentative landmark not confirmed within this many scans of its
                                  first sighting is deleted (0 = never; default 40): promote_hits
                                  sightings within promote_scans scans */
    float evidence_margin_m; /**< keep this far inside the footprint for negative evidence */
    float p_detect;          /**< the misses in the weights: the sensor's probability of detecting a
                                  landmark in its footprint (seen at the previous scan, where
                                  p_redetect is set). A confirmed landmark the particle expects in
                                  view (as delete_misses does) weighs it by log(p_detect) when
                                  matched and log(1 - p_detect) when missed (docs/algorithm.md 6);
                                  0 (default): off, [0, 1) */
    float p_redetect;        /**< with p_detect: the probability of detecting a confirmed landmark
                                  not seen at the previous scan - a real sensor's misses persist (a
                                  post behind a car stays behind it), so a miss after a miss weighs
                                  log(1 - p_redetect), a miss after a sighting log(1 - p_detect);
                                  0 (default): p_detect (misses independent), [0, 1) */
    uint8_t retire_misses;   /**< a confirmed landmark contradicted in this many scans since its last
                                  sighting is deleted (0 = never, the default): contradicted when an
                                  observation within retire_chi2 of it went to another landmark or
                                  started one, and no observation within retire_chi2 was ignored
                                  (docs/algorithm.md 7). For sensors whose misses are independent
                                  (no occlusion): the simulations. Off while localising */
    float retire_chi2;       /**< Mahalanobis^2 of an observation to a landmark that counts as near
                                  it for retirement (default 30) */
    uint8_t band_new_scans;  /**< the band's new landmarks: an observation in the ignore band of
                                  its nearest landmark (beyond gate_chi2, within new_chi2) starts a
                                  landmark (tentative under promote_hits) when that landmark was
                                  seen within the last band_new_scans scans and lies at least
                                  band_new_sep_m from it - a landmark just seen is not displaced
                                  by drift, so what lies in its band is another one
                                  (docs/algorithm.md 7, "The band's new landmarks"); 0 = off
                                  (default), 1..255 */
    float band_new_sep_m;    /**< with band_new_scans: the least distance in metres between the
                                  observation and that landmark (the detector's resolution: a
                                  split detection of one object lies nearer); default 0.5, >= 0 */

    /* resampling */
    float resample_ess_frac; /**< resample when ESS < frac * n_particles (paper: 0.75) */

    /* L-SLAM dense filter */
    uint16_t active_slots;  /**< K: 1..LSLAM_MAX_ACTIVE (lslam-exact uses LSLAM_MAX_ACTIVE) */
    uint16_t active_window; /**< scans a landmark stays active after its last sighting (lslam) */
    float ci_w_min;         /**< covariance-intersection weight range at re-entry */
    float ci_w_max;
    uint8_t ci_split;       /**< 1: inflate only the robot-correlated part of a frozen landmark */

    uint8_t condition_translation; /**< L-SLAM: condition the translation on the heading increment */
    uint8_t heading_proposal;      /**< L-SLAM: draw the heading at each scan from the proposal that
                                        includes the scan (FastSLAM 2.0's idea on the 1-D heading) */
    uint8_t sampled_association;   /**< L-SLAM, unknown association: 1 ranks each observation's
                                        candidates at a position drawn per particle from its filter
                                        (the landmarks conditioned on it), so that particles try
                                        different associations where the map is ambiguous; 0 at
                                        the mean (default; docs/algorithm.md 6) */
    uint8_t joint_compat;          /**< L-SLAM, unknown association: the joint compatibility
                                        search (JCBB; docs/algorithm.md 7a) chooses the scan's
                                        pairings - 0 off (default), 1 where the scan is ambiguous,
                                        2 at every scan; at most LSLAM_JOINT_MAX observations and
                                        LSLAM_JOINT_BUDGET joint tests */

    /* lslam-paper */
    float smooth_gain_min; /**< stop the backward pass when sqrt(|det C_k|) falls below this */

    /* physical limits of the inputs: beyond them a sample is refused (LSLAM_ERR_LIMIT) */
    float max_speed_mps;   /**< |wheel speed| (default 50) */
    float max_steer_rad;   /**< car: |steering| (default LSLAM_MAX_STEER_RAD, at most that) */
    float max_yaw_rate_rps; /**< rate model: |yaw rate| (default 10 rad/s) */
    float standstill_mps;   /**< odometry as it comes: a held control with |speed| at most this
                                 (and, in the rate model, |yaw rate| at most standstill_rps) is the
                                 vehicle standing - no motion, no process noise over its interval
                                 (counted in standstill); 0 (default): off */
    float standstill_rps;   /**< rate model: the yaw rate below which a standing robot's gyro or
                                 wheel-difference bias is taken for none */
    float max_obs_range_m; /**< an observation farther is impossible for the sensor (default 1000;
                                max_range_m only ignores detections beyond it) */
    float min_obs_range_m; /**< an observation closer is impossible too (default 0.01) */
    uint32_t max_gap_ms;   /**< an interval between samples longer than this is a gap in the data:
                                the motion is integrated over max_gap_ms only (time_gaps counts it;
                                default 1000) */
} lslam_params_t;

/** A landmark record. For FastSLAM, lslam-paper and frozen L-SLAM landmarks, m/P hold the
 *  estimate; for an active L-SLAM landmark the estimate is in the dense filter (slot). */
typedef struct {
    float m[2];         /**< mean, world frame [m] */
    float P[3];         /**< covariance {xx, xy, yy} [m^2] */
    float Pdep[3];      /**< frozen L-SLAM landmark: the part of P explained by the robot position
                             at freezing, C Ppp^-1 C^T (split covariance intersection) */
    uint32_t id;        /**< known-association id; under unknown association a filter-assigned
                             identity (1, 2, ... per run, kept by copies), so a particle's history
                             names its landmarks (lslam_obs_landmark) */
    uint32_t last_seen; /**< scan number of the last sighting */
    uint16_t next;      /**< next landmark in the same grid bucket */
    int16_t cx, cy;     /**< grid cell */
    uint16_t slot;      /**< dense slot or LSLAM_NONE */
    uint8_t hits;       /**< sightings (saturating) */
    uint8_t misses;     /**< tentative: unexplained misses in view; confirmed: scans contradicted
                             since the last sighting (retire_misses) */
    uint8_t confirmed;
    uint8_t age;        /**< tentative: scans since its first sighting (saturating) */
} lslam_landmark_t;

#if LSLAM_WITH_PAPER
/** lslam-paper: the robot part of a landmark's own [p; theta] filter, valid at step `stamp`. */
typedef struct {
    float p[2];   /**< robot position copy */
    float Ppp[3]; /**< its covariance {xx, xy, yy} */
    float Ppt[4]; /**< robot-landmark cross-covariance, row-major [p][theta] */
    uint32_t stamp;
} lslam_paper_lm_t;

/** lslam-paper: one past observation step of the robot track (ring buffer entry). */
typedef struct {
    float p[2];    /**< p_{k|k} */
    float P[3];    /**< P_{k|k} */
    float Q[3];    /**< process noise accumulated from step k to step k+1 */
    float cq[3];   /**< the particle's running sum of Q at step k */
    uint16_t n_obs;
    uint16_t lm[LSLAM_SMOOTH_OBS]; /**< landmarks observed at step k */
} lslam_track_entry_t;
#endif

/** One particle. Only the used parts are copied on resampling. */
typedef struct {
    float pose[3];  /**< x, y, phi: sampled pose (FastSLAM), or mean position + sampled heading */
    float Ppose[6]; /**< FastSLAM 2.0 pose covariance {xx, xy, xphi, yy, yphi, phiphi} */
    uint16_t n_lm;
    uint16_t n_active; /**< dense slots in use */
    uint16_t n_tent;   /**< tentative landmarks */
    uint16_t pad_;
    float hp[3];    /**< heading proposal: {var(eta), cov(p_x, eta), cov(p_y, eta)} of the heading
                         deviation eta accumulated since the last scan */
    float cum_u[2]; /**< lslam-paper: running sum of the robot increments B u */
    float cum_q[3]; /**< lslam-paper: running sum of the process noise Q */
    uint16_t grid[LSLAM_GRID_BUCKETS];
    uint16_t tent[LSLAM_MAX_TENTATIVE];
    uint16_t slot_lm[LSLAM_MAX_ACTIVE];
    lslam_landmark_t lm[LSLAM_MAX_LANDMARKS];
    float x[LSLAM_DENSE_DIM];                   /**< dense mean [p, slot 0, slot 1, ...] */
    float P[LSLAM_DKF_PACKED(LSLAM_DENSE_DIM)]; /**< its packed upper triangle, capacity dense_stride */
#if LSLAM_WITH_PAPER
    lslam_paper_lm_t plm[LSLAM_MAX_LANDMARKS];
    lslam_track_entry_t track[LSLAM_SMOOTH_WINDOW];
    uint16_t track_head; /**< index of the newest entry */
    uint16_t track_len;
#endif
} lslam_particle_t;

/** Non-fatal events, summed over particles and steps. */
typedef struct {
    uint32_t controls;        /**< accepted control samples */
    uint32_t scans;           /**< accepted observation calls */
    uint32_t resamples;       /**< scans that resampled */
    uint32_t matched;         /**< observations matched to a landmark (all particles) */
    uint32_t new_landmarks;   /**< landmarks started */
    uint32_t ignored;         /**< observations in the ignore band (gate < d^2 < new) */
    uint32_t out_of_range;    /**< observations beyond max_range_m */
    uint32_t conflicts;       /**< candidate lost to another observation of the same scan */
    uint32_t joint_runs;      /**< joint compatibility searches run (a particle's scan each) */
    uint32_t joint_unpaired;  /**< observations with candidates the joint search left unmatched */
    uint32_t joint_cut;       /**< joint searches cut short by LSLAM_JOINT_BUDGET */
    uint32_t pool_full;       /**< landmark not started: landmark or tentative pool full */
    uint32_t dense_full;      /**< active landmark evicted because all slots were taken */
    uint32_t frozen;          /**< landmarks moved from the dense filter to the frozen store */
    uint32_t reentered;       /**< frozen landmarks merged back by covariance intersection */
    uint32_t deleted;         /**< tentative landmarks deleted by negative evidence */
    uint32_t evicted;         /**< tentative landmarks evicted (oldest first) from a 3/4-full list */
    uint32_t promoted;        /**< tentative landmarks confirmed */
    uint32_t rejected_inputs; /**< calls refused (bad value, limit, time backwards, capacity) */
    uint32_t out_of_limits;   /**< of those: a value beyond its physical limit (LSLAM_ERR_LIMIT) */
    uint32_t time_gaps;       /**< intervals longer than max_gap_ms (integrated over max_gap_ms) */
    uint32_t numeric_faults;  /**< particles whose state became non-finite (weight set to 0) */
    uint32_t psd_repairs;     /**< covariance diagonals clamped back to positive */
    uint32_t weight_resets;   /**< scans where every particle had zero weight */
    uint32_t capped;          /**< matched observations left out of the update by max_updates */
    uint32_t eta_first;       /**< particle scans whose heading deviation was drawn before the
                                   dense update (the cheaper order there, docs/algorithm.md 3d) */
    uint32_t unmapped;        /**< observations no landmark explained, not started (localise) */
    uint32_t standstill;      /**< intervals the vehicle stood (standstill_mps): no motion integrated */
    uint32_t retired;         /**< confirmed landmarks deleted as contradicted (retire_misses) */
    uint32_t band_started;    /**< band observations started as landmarks (band_new_scans; among
                                   new_landmarks, not among ignored) */
} lslam_counters_t;

/** Scratch space of one step (part of the state so nothing big lives on the stack). */
typedef struct {
    float z[LSLAM_MAX_OBS][2];  /**< observation relative position in the world frame */
    float Q[LSLAM_MAX_OBS][3];  /**< its covariance */
    float rb[LSLAM_MAX_OBS][2]; /**< range, bearing */
    float wpt[LSLAM_MAX_OBS][2]; /**< world position of each observation */
    lslam_assoc_t as;           /**< association of the particle being processed */
    uint16_t n_upd;             /**< lslam-paper: landmarks this scan updated or started */
    uint16_t upd[LSLAM_SMOOTH_OBS];
    float M[(LSLAM_DKF_PASS_ROWS + 3) * LSLAM_DENSE_DIM]; /**< dense update: H P of a pass (and the deviation's row) */
    float G[(LSLAM_DKF_PASS_ROWS + 3) * LSLAM_DENSE_DIM]; /**< dense update: the gains of a pass (and the draw's) */
    float W[LSLAM_PROPOSAL_STACK * LSLAM_PROPOSAL_STACK]; /**< the heading proposal's stacked innovation */
    uint16_t ua[LSLAM_MAX_OBS];      /**< heading proposal: each match's block in the dense state */
    float uz[2 * LSLAM_MAX_OBS];     /**< its relative position */
    float uQ[3 * LSLAM_MAX_OBS];     /**< its noise */
    float uJ[2 * LSLAM_MAX_OBS];     /**< its derivative by the heading deviation */
    uint16_t id_hint[LSLAM_MAX_OBS]; /**< known association: where the last particle had each id */
    lslam_assoc_draw_t adraw;        /**< sampled association: the particle's drawn position */
} lslam_scratch_t;

/** The odometry since the last scan as the pose Gaussian of the measured controls (the heading
 *  proposal's [p, eta], FastSLAM 2.0's pose), pre-integrated once for every particle
 *  (docs/algorithm.md section 3c). Every quantity of lslam_proposal_interval at heading phi is
 *  the one at heading 0 rotated by phi, so the whole interval is integrated in the frame of the
 *  heading at its start, the same for every particle, and applied to each particle once, rotated
 *  by its own heading. */
typedef struct {
    float du[2];  /**< mean translation with the measured controls, in the start frame */
    float G[2];   /**< the translation's derivative by the heading deviation eta (start frame) */
    float P[3];   /**< position noise {xx, xy, yy} accumulated over the interval (start frame) */
    float h[3];   /**< {var eta, cov(px, eta), cov(py, eta)} accumulated (start frame) */
    float dphi;   /**< heading increment with the measured controls */
    uint32_t n;   /**< motion steps integrated (0: nothing pending) */
} lslam_interval_t;

struct lslam_variant; /* the filter kind's function table (src/internal.h) */
typedef struct lslam_variant lslam_variant_t;

/** The filter state. Place it in static memory (it is large: lslam_filter_sizeof()).
 *  Every field is private: the struct is visible only so that it can live in .bss. Read it
 *  through the accessors (lslam_estimate, lslam_best_particle, lslam_particle_pose,
 *  lslam_particle_pos_cov, lslam_landmark_count/get, lslam_counters, lslam_particle_parent,
 *  lslam_obs_landmark); write it only through lslam_init/control/observe. */
typedef struct {
    lslam_params_t prm;
    const lslam_variant_t *variant; /* the kind's functions (set by lslam_init) */
    lslam_rng_t rng;
    int64_t t_us;     /**< time of the state */
    float v_mps;      /**< held control: speed */
    float u1;         /**< held control: steering (car) or yaw rate (rate model) */
    uint8_t have_control;
    uint8_t initialised;
    uint16_t dense_stride; /**< capacity of the dense covariance's packed rows: 3 + 2 * active_slots */
    uint32_t scan;         /**< observation calls processed */
    float grid_inv_cell;   /**< 1 / grid cell size */
    uint32_t next_id;      /**< next landmark identity under unknown association */
    uint16_t n_last_obs;   /**< observations of the last lslam_observe() call */
    lslam_pf_t pf;         /**< weights, resampling bookkeeping, last step's parents */
    uint32_t obs_lm[LSLAM_MAX_PARTICLES][LSLAM_MAX_OBS]; /**< last call: landmark id particle i's
                                               history used observation k for, or LSLAM_ID_UNKNOWN */
    lslam_counters_t cnt;
    lslam_interval_t ival;  /**< the heading proposal's odometry since the last scan, not yet
                                 applied to the particles (the accessors apply it) */
    lslam_scratch_t scratch;
    lslam_particle_t particle[LSLAM_MAX_PARTICLES];
} lslam_filter_t;

/** Fill sound defaults for `kind` (ACFR car, sim-like noise; see docs/algorithm.md). O(1). */
void lslam_params_default(lslam_params_t *prm, lslam_filter_kind_t kind);


/** Check a parameter set as lslam_init() does; `why` (may be NULL) names the first parameter
 *  refused, its value and its allowed range. Pure, O(1).
 *  @return LSLAM_OK, LSLAM_ERR_CONFIG (refused), LSLAM_ERR_ARG (prm NULL). */
lslam_status_t lslam_params_check(const lslam_params_t *prm, lslam_param_error_t *why);

/** Check parameters and reset the filter to `start` (known pose, zero covariance). O(P).
 *  A macro: it passes the caller's LSLAM_BUILD_KEY and sizeof(lslam_filter_t) to
 *  lslam_init_build(), which refuses a caller compiled with other capacities than the library.
 *  @return LSLAM_ERR_ARG (a NULL pointer), LSLAM_ERR_NUMERIC (a non-finite start pose),
 *  LSLAM_ERR_CONFIG (a parameter refused: lslam_params_check() says which), LSLAM_ERR_BUILD
 *  (the caller's capacities are not the library's: lslam_build_key()); on error nothing
 *  changed (for LSLAM_ERR_BUILD not a byte of *f is read or written). */
#define lslam_init(f, prm, start, seed) \
    lslam_init_build((f), (prm), (start), (seed), LSLAM_BUILD_KEY, sizeof(lslam_filter_t))
LSLAM_NODISCARD lslam_status_t lslam_init_build(lslam_filter_t *f, const lslam_params_t *prm, const lslam_pose_t *start,
                                uint64_t seed, uint32_t build_key, size_t filter_bytes);

/** The LSLAM_BUILD_KEY the library was compiled with (config.h: one number for its capacities).
 *  O(1). */
uint32_t lslam_build_key(void);

/** A global start: after lslam_init and before the first scan, every particle's pose drawn
 *  uniformly over the rectangle [lo, hi] (lo[0..1], hi[0..1]: x, y [m]) and its heading turned
 *  from the start's by an angle drawn over [lo[2], hi[2]] [rad] - an interval of 2 pi or more is
 *  the whole heading circle (an unknown heading), a narrow one a heading known within it - from
 *  the filter's own generator (a seed gives one spread); the weights stay equal. Each particle's
 *  position starts exact at its draw (the spread is the particles'), so convergence takes
 *  particles enough to put some near the truth (docs/maps.md). With a map (lslam_map_load) and
 *  prm.localise, a localisation of unknown start. O(P).
 *  @return LSLAM_OK; LSLAM_ERR_ARG (NULL); LSLAM_ERR_STATE (not initialised, or a scan already);
 *  LSLAM_ERR_NUMERIC (a bound not finite, lo above hi). */
LSLAM_NODISCARD lslam_status_t lslam_spread(lslam_filter_t *f, const float lo[3], const float hi[3]);

/** An odometry sample at t_us: the motion since the previous event is integrated with the
 *  previous control (zero-order hold; over at most max_gap_ms), then (v, u1) is held until the
 *  next event. O(P). Samples from several sensors, or out of order, go through the runner
 *  (runner.h). A sample at the filter's time is accepted (its control replaces the held one).
 *  v_mps is the speed; u1 the second control of the vehicle's motion model (prm.vehicle.motion): the
 *  steering angle [rad] of a car, the yaw rate [rad/s] of the rate model.
 *  @return LSLAM_OK; LSLAM_ERR_ARG (f NULL); LSLAM_ERR_STATE (not initialised);
 *  LSLAM_ERR_NUMERIC (a value not finite); LSLAM_ERR_LIMIT (|v| > max_speed_mps, |u1| >
 *  max_steer_rad or max_yaw_rate_rps); LSLAM_ERR_TIME (t_us earlier than the filter time). On error nothing changed;
 *  NUMERIC, LIMIT and TIME count in rejected_inputs, LIMIT in out_of_limits too. */
LSLAM_NODISCARD lslam_status_t lslam_control(lslam_filter_t *f, int64_t t_us, float v_mps, float u1);

/** A scan at t_us with n observations (n may be 0: a scan that saw nothing). The motion up to
 *  t_us is integrated first. A scan with more than LSLAM_MAX_OBS observations may be split into
 *  several calls with the same t_us. `rep` may be NULL. Cost: see the top of this file.
 *  @return LSLAM_OK; LSLAM_ERR_ARG (f NULL, or obs NULL with n > 0); LSLAM_ERR_STATE (not
 *  initialised); LSLAM_ERR_CAPACITY (n > LSLAM_MAX_OBS); LSLAM_ERR_NUMERIC (an observation with
 *  a non-finite value, range <= 0 or |bearing| > pi); LSLAM_ERR_LIMIT (range > max_obs_range_m or
 *  < min_obs_range_m, or a bearing outside the field of view fov_rad by more than 5
 *  sigma_bearing_rad); LSLAM_ERR_TIME (t_us earlier than the filter
 *  time). On error nothing changed; every one but ARG and STATE counts in rejected_inputs. */
LSLAM_NODISCARD lslam_status_t lslam_observe(lslam_filter_t *f, int64_t t_us, const lslam_obs_t *obs, uint16_t n,
                             lslam_step_report_t *rep);

/** An odometry sample with an external heading (heading aiding: a compass, a gyro-aided attitude,
 *  or the true heading in the oracle tests). Like lslam_control(), but the heading of every
 *  particle at t_us becomes phi_rad instead of a sample: for the L-SLAM variants the translation
 *  of the interval is conditioned on that heading increment exactly as on a sampled one, so given
 *  the heading history the filter is the exact linear-Gaussian one. FastSLAM variants take
 *  phi_rad as the new heading after their usual motion step. O(P).
 *  @return as lslam_control(); LSLAM_ERR_NUMERIC also for a non-finite phi_rad. */
LSLAM_NODISCARD lslam_status_t lslam_control_aided(lslam_filter_t *f, int64_t t_us, float v_mps, float u1, float phi_rad);

/** Weighted mean pose (circular mean heading) and the mixture covariance of the position
 *  {xx, xy, yy} (cov may be NULL). O(P).
 *  @return LSLAM_OK; LSLAM_ERR_ARG (f or mean NULL); LSLAM_ERR_STATE (not initialised);
 *  LSLAM_ERR_NUMERIC (the weights sum to zero: not reachable after a step). */
lslam_status_t lslam_estimate(const lslam_filter_t *f, lslam_pose_t *mean, float cov[3]);

/** Index of the particle with the largest weight (0 for NULL or an uninitialised filter). O(P). */
uint16_t lslam_best_particle(const lslam_filter_t *f);

/** The log weight of a particle relative to the heaviest after the last step (0 for the heaviest
 *  and for every particle after a resampling; -INFINITY for a faulted particle, a bad index, NULL
 *  or an uninitialised filter), as the 6-DoF lslam3_log_weight(). O(1). */
float lslam_log_weight(const lslam_filter_t *f, uint16_t particle);

/** Pose of one particle: x, y (its mean position for L-SLAM) and its heading. O(1).
 *  @return LSLAM_OK, LSLAM_ERR_ARG (NULL, a bad index or an uninitialised filter). */
lslam_status_t lslam_particle_pose(const lslam_filter_t *f, uint16_t particle, lslam_pose_t *out);

/** The history of the last lslam_observe() call, for replay tools that follow one particle's
 *  lineage (a smoother, an association log) without copying particle state. O(1).
 *  lslam_particle_parent(): the particle whose state particle i now holds was that index before
 *  the call's resampling (i itself when nothing was resampled; 0xFFFF for a bad index).
 *  lslam_obs_landmark(): the id of the landmark that particle i's history matched or started with
 *  observation k of that call; LSLAM_ID_UNKNOWN when the observation was out of range, in the
 *  ignore band, lost a conflict or found the pool full. */
uint16_t lslam_particle_parent(const lslam_filter_t *f, uint16_t particle);
uint32_t lslam_obs_landmark(const lslam_filter_t *f, uint16_t particle, uint16_t k);

/** The L-SLAM translation model of one interval (what the filter adds to a particle's position
 *  mean u and covariance Q): dt seconds at heading phi with measured controls (v, s), given the
 *  heading increment dphi of the interval - conditioned on it when prm->condition_translation
 *  (docs/algorithm.md section 2). `external`: dphi is the vehicle's increment given from outside
 *  (lslam_control_aided: a heading reference), not one the particle drew from its motion model;
 *  the conditioning is then relinearised once at the conditioned control, since the measured
 *  control it is first linearised at carries the same noise as the residual. Pure, O(1); replay
 *  tools use it to rebuild a lineage. */
void lslam_translation_given(const lslam_params_t *prm, float phi, float dt, float v, float s, float dphi,
                             int external, float u[2], float Q[3]);

/** The heading proposal's model of one interval (what the default `lslam` filter does between
 *  scans): dt seconds at heading phi with measured controls (v, s). Adds the interval's
 *  position noise to P {xx, xy, yy} and updates h {var eta, cov(px, eta), cov(py, eta)} of the
 *  heading deviation eta accumulated since the last scan, both propagated through the heading's
 *  effect on the translation; du and dphi are the increments with the measured controls
 *  (docs/algorithm.md section 3b). Pure, O(1); the smoothers use it to rebuild a lineage. */
void lslam_proposal_interval(const lslam_params_t *prm, float phi, float dt, float v, float s, float P[3],
                             float h[3], float du[2], float *dphi);


/** Adds one motion step (dt seconds, measured controls (v, s)) to the interval: one
 *  lslam_proposal_interval step at the interval's own heading increment. Pure, O(1). */
void lslam_interval_add(const lslam_params_t *prm, lslam_interval_t *iv, float dt, float v, float s);

/** Applies the interval to one particle: its pose (x, y, phi at the interval's start), position
 *  covariance P {xx, xy, yy} and heading deviation h {var eta, cov(px, eta), cov(py, eta)} become
 *  what the interval's steps one by one at that particle's headings give, up to float rounding.
 *  One sincos, O(1). */
void lslam_interval_apply(const lslam_interval_t *iv, float pose[3], float P[3], float h[3]);

/** Position covariance {xx, xy, yy} of one particle's own estimate (0 for FastSLAM 1.0). O(1).
 *  @return LSLAM_OK, LSLAM_ERR_ARG (NULL, a bad index or an uninitialised filter). */
lslam_status_t lslam_particle_pos_cov(const lslam_filter_t *f, uint16_t particle, float cov[3]);

/** Landmark estimate as seen from outside. */
typedef struct {
    float m[2];
    float P[3];
    uint32_t id;
    uint8_t confirmed;
    uint8_t active;
} lslam_landmark_est_t;

/** Number of landmarks of a particle (0 when the index is out of range). O(1). */
uint16_t lslam_landmark_count(const lslam_filter_t *f, uint16_t particle);

/** Landmark i of a particle. O(1).
 *  @return LSLAM_OK, LSLAM_ERR_ARG (NULL, a bad particle or landmark index, not initialised). */
lslam_status_t lslam_landmark_get(const lslam_filter_t *f, uint16_t particle, uint16_t i,
                                  lslam_landmark_est_t *out);

/** The event counters since lslam_init() (NULL for f NULL). O(1). */
const lslam_counters_t *lslam_counters(const lslam_filter_t *f);

/** sizeof(lslam_filter_t) (for tools that report the footprint). O(1). */
size_t lslam_filter_sizeof(void);

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_FILTER_H */
