/**
 * @file config.h
 * @brief Compile-time capacities of the lslam core.
 *
 * Every pool in the filter state is a fixed array sized here. Override any value with -D on the
 * compiler line or by defining LSLAM_USER_CONFIG to the name of a header that defines them, e.g.
 * -DLSLAM_USER_CONFIG='"my_lslam_config.h"'. Values are range-checked below with #error.
 *
 * The defaults are a host (desktop / replay) configuration: they leave room for the exact
 * reference filter (lslam-exact) on the simulated maps. ports/cortex-m4/lslam_user_config.h is a
 * small firmware configuration (16 particles x 128 landmarks).
 */
#ifndef LSLAM_CONFIG_H
#define LSLAM_CONFIG_H

#include <stdint.h> /* LSLAM_BUILD_KEY is a uint32_t */

#ifdef LSLAM_USER_CONFIG
#include LSLAM_USER_CONFIG
#endif

/** Particles in the pool (the run-time count is at most this). */
#ifndef LSLAM_MAX_PARTICLES
#define LSLAM_MAX_PARTICLES 100
#endif

/** Landmarks per particle (tentative + confirmed, active + frozen). */
#ifndef LSLAM_MAX_LANDMARKS
#define LSLAM_MAX_LANDMARKS 1024
#endif

/** Landmark slots of the dense per-particle Kalman filter of the L-SLAM variants. The dense
 *  state is [p (2), K slots (2 each)]; its covariance takes (2 + 2K)^2 floats per particle. */
#ifndef LSLAM_MAX_ACTIVE
#define LSLAM_MAX_ACTIVE 96
#endif

/** Tentative (not yet confirmed) landmarks per particle: the ones negative evidence is checked
 *  for at every scan. */
#ifndef LSLAM_MAX_TENTATIVE
#define LSLAM_MAX_TENTATIVE 64
#endif

/** Observations accepted by one call of lslam_observe(). */
#ifndef LSLAM_MAX_OBS
#define LSLAM_MAX_OBS 64
#endif

/** Beams of one laser scan accepted by the feature detectors (detect.h). The ACFR SICK scans
 *  have 361 (180 deg at 0.5 deg). */
#ifndef LSLAM_MAX_BEAMS
#define LSLAM_MAX_BEAMS 361
#endif

/** Association candidates kept per observation (the nearest by Mahalanobis distance). */
#ifndef LSLAM_MAX_CANDIDATES
#define LSLAM_MAX_CANDIDATES 6
#endif

/** Observations of one scan in the joint compatibility test (unknown association, the
 *  parameter joint_compat; docs/algorithm.md section 7a): its scratch holds the Cholesky factor
 *  of their stacked innovations' covariance, (3 J)(3 J + 1) / 2 floats for J = this value. */
#ifndef LSLAM_JOINT_MAX
#define LSLAM_JOINT_MAX 12
#endif

/** Joint tests (one candidate pairing added to a hypothesis) the search may spend on one
 *  particle's scan: what bounds its cost. Once spent, the best hypothesis found so far is used. */
#ifndef LSLAM_JOINT_BUDGET
#define LSLAM_JOINT_BUDGET 256
#endif

/** Buckets of the per-particle spatial hash grid (a power of two). */
#ifndef LSLAM_GRID_BUCKETS
#define LSLAM_GRID_BUCKETS 512
#endif

/** Build the lslam-paper comparison variant (per-landmark [p; theta] filters + smoothing).
 *  It costs 40 bytes per landmark and a smoothing ring buffer per particle; firmware builds
 *  normally leave it out. */
#ifndef LSLAM_WITH_PAPER
#define LSLAM_WITH_PAPER 1
#endif

/** lslam-paper: past observation steps held for the backward smoothing pass. */
#ifndef LSLAM_SMOOTH_WINDOW
#define LSLAM_SMOOTH_WINDOW 32
#endif

/** lslam-paper: landmarks remembered per past step for the smoothing pass. */
#ifndef LSLAM_SMOOTH_OBS
#define LSLAM_SMOOTH_OBS 16
#endif

/** Runner (runner.h): odometry samples held at once while waiting for the latency window. */
#ifndef LSLAM_RUNNER_ODOM
#define LSLAM_RUNNER_ODOM 64
#endif

/** Runner: scans held at once (each with room for LSLAM_MAX_OBS observations). */
#ifndef LSLAM_RUNNER_SCANS
#define LSLAM_RUNNER_SCANS 8
#endif

/** 1: the tree detector can reproduce detectTreesI16's double-precision angle tests
 *  (lslam_tree_params_t.reference_rounding); 0 leaves them out - and with them every double
 *  operation of the core (firmware: no software double on a single-precision FPU). */
#ifndef LSLAM_DETECT_REFERENCE
#define LSLAM_DETECT_REFERENCE 1
#endif

/** 6-DoF filters (filter3.h): landmarks held in a particle's dense filter at once. */
#ifndef LSLAM3_MAX_ACTIVE
#define LSLAM3_MAX_ACTIVE 32
#endif

/** 6-DoF filters: landmarks a particle holds in all (in its dense filter and, for the bounded
 *  variant, frozen: 15 numbers each). At least LSLAM3_MAX_ACTIVE. */
#ifndef LSLAM3_MAX_LANDMARKS
#define LSLAM3_MAX_LANDMARKS 320
#endif

/** 6-DoF filters: observations per scan (at most LSLAM_MAX_OBS). */
#ifndef LSLAM3_MAX_OBS
#if LSLAM_MAX_OBS < 32
#define LSLAM3_MAX_OBS LSLAM_MAX_OBS
#else
#define LSLAM3_MAX_OBS 32
#endif
#endif

/* ---- range checks ---------------------------------------------------------------------- */
#if LSLAM_MAX_PARTICLES < 1 || LSLAM_MAX_PARTICLES > 4096
#error "LSLAM_MAX_PARTICLES must be in [1, 4096]"
#endif
#if LSLAM_MAX_LANDMARKS < 2 || LSLAM_MAX_LANDMARKS > 65000
#error "LSLAM_MAX_LANDMARKS must be in [2, 65000] (indices are uint16_t)"
#endif
#if LSLAM_MAX_ACTIVE < 1 || LSLAM_MAX_ACTIVE > 512 || LSLAM_MAX_ACTIVE > LSLAM_MAX_LANDMARKS
#error "LSLAM_MAX_ACTIVE must be in [1, 512] and at most LSLAM_MAX_LANDMARKS"
#endif
#if LSLAM_MAX_TENTATIVE < 1 || LSLAM_MAX_TENTATIVE > LSLAM_MAX_LANDMARKS
#error "LSLAM_MAX_TENTATIVE must be in [1, LSLAM_MAX_LANDMARKS]"
#endif
#if LSLAM_MAX_OBS < 1 || LSLAM_MAX_OBS > 1024
#error "LSLAM_MAX_OBS must be in [1, 1024]"
#endif
#if LSLAM_MAX_CANDIDATES < 1 || LSLAM_MAX_CANDIDATES > 64
#error "LSLAM_MAX_CANDIDATES must be in [1, 64]"
#endif
#if LSLAM_MAX_OBS * LSLAM_MAX_CANDIDATES > 65535
#error "LSLAM_MAX_OBS * LSLAM_MAX_CANDIDATES must be at most 65535 (candidate pairs are counted in uint16_t)"
#endif
#if LSLAM_JOINT_MAX < 1 || LSLAM_JOINT_MAX > 64
#error "LSLAM_JOINT_MAX must be in [1, 64]"
#endif
#if LSLAM_JOINT_BUDGET < 1 || LSLAM_JOINT_BUDGET > 65535
#error "LSLAM_JOINT_BUDGET must be in [1, 65535]"
#endif
#if LSLAM_GRID_BUCKETS < 8 || LSLAM_GRID_BUCKETS > 65536 || \
    (LSLAM_GRID_BUCKETS & (LSLAM_GRID_BUCKETS - 1)) != 0
#error "LSLAM_GRID_BUCKETS must be a power of two in [8, 65536]"
#endif
#if LSLAM_WITH_PAPER != 0 && LSLAM_WITH_PAPER != 1
#error "LSLAM_WITH_PAPER must be 0 or 1"
#endif
#if LSLAM_SMOOTH_WINDOW < 1 || LSLAM_SMOOTH_WINDOW > 1024
#error "LSLAM_SMOOTH_WINDOW must be in [1, 1024]"
#endif
#if LSLAM_SMOOTH_OBS < 1 || LSLAM_SMOOTH_OBS > LSLAM_MAX_OBS
#error "LSLAM_SMOOTH_OBS must be in [1, LSLAM_MAX_OBS]"
#endif

#if LSLAM_RUNNER_ODOM < 1 || LSLAM_RUNNER_ODOM > 255 || LSLAM_RUNNER_SCANS < 1 || LSLAM_RUNNER_SCANS > 255
#error "LSLAM_RUNNER_ODOM and LSLAM_RUNNER_SCANS must be in [1, 255] (slot indices are uint8_t)"
#endif

#if LSLAM_DETECT_REFERENCE != 0 && LSLAM_DETECT_REFERENCE != 1
#error "LSLAM_DETECT_REFERENCE must be 0 or 1"
#endif
#if LSLAM_MAX_BEAMS < 2 || LSLAM_MAX_BEAMS > 8192
#error "LSLAM_MAX_BEAMS must be in [2, 8192]"
#endif

#if LSLAM3_MAX_ACTIVE < 1 || LSLAM3_MAX_ACTIVE > 512
#error "LSLAM3_MAX_ACTIVE must be in [1, 512]"
#endif
#if LSLAM3_MAX_LANDMARKS < LSLAM3_MAX_ACTIVE || LSLAM3_MAX_LANDMARKS > 65000
#error "LSLAM3_MAX_LANDMARKS must be in [LSLAM3_MAX_ACTIVE, 65000]"
#endif
#if LSLAM3_MAX_OBS < 1 || LSLAM3_MAX_OBS > LSLAM_MAX_OBS
#error "LSLAM3_MAX_OBS must be in [1, LSLAM_MAX_OBS] (the association bookkeeping is sized by LSLAM_MAX_OBS)"
#endif

/** Rows of the proposal's stacked innovation covariance: a scan whose matched observations
 *  have at most this many components together (planar: 2 each, 6-DoF: 3 each) draws the
 *  heading or rotation deviation from its posterior before the dense update, which then runs
 *  without it (docs/algorithm.md 3d); a larger one updates the dense state augmented with it.
 *  Its workspace takes this squared floats per filter. */
/** 6-DoF L-SLAM's revisit registration (lslam3_params_t.revisit_min): scans of history it keeps
 *  (each scan's first new landmark id and the distance travelled; revisit_young_scans below it),
 *  and the offsets it weighs in one particle's scan at most (the pairs of a young and an old
 *  landmark near each other). */
#ifndef LSLAM3_REVISIT_RING
#define LSLAM3_REVISIT_RING 1024
#endif
#ifndef LSLAM3_REVISIT_VOTES
#define LSLAM3_REVISIT_VOTES 256
#endif
#if LSLAM3_REVISIT_RING < 2 || LSLAM3_REVISIT_RING > 65535 || LSLAM3_REVISIT_VOTES < 1 || LSLAM3_REVISIT_VOTES > 65535
#error "LSLAM3_REVISIT_RING must be in [2, 65535], LSLAM3_REVISIT_VOTES in [1, 65535]"
#endif

#ifndef LSLAM_PROPOSAL_STACK
#define LSLAM_PROPOSAL_STACK 24
#endif
#if LSLAM_PROPOSAL_STACK < 3 || LSLAM_PROPOSAL_STACK > 96
#error "LSLAM_PROPOSAL_STACK must be in [3, 96]"
#endif

/** Rows of the dense filters' update passes: a scan's observations are applied in passes of
 *  LSLAM_DKF_PASS_ROWS / D (D = 2 planar, 3 6-DoF), each one's gain from the
 *  covariance as the earlier ones of the pass leave it, the covariance updated once with all of
 *  them (docs/algorithm.md 3e). Their workspaces take (LSLAM_DKF_PASS_ROWS + 3) rows of the
 *  dense state each. */
#ifndef LSLAM_DKF_PASS_ROWS
#define LSLAM_DKF_PASS_ROWS 8
#endif
#if LSLAM_DKF_PASS_ROWS < 3 || LSLAM_DKF_PASS_ROWS > 12
#error "LSLAM_DKF_PASS_ROWS must be in [3, 12] (a pass holds at least one 6-DoF observation)"
#endif

/** Floats of a symmetric n x n matrix kept as its packed upper triangle (the dense filters'
 *  covariance). */
#define LSLAM_DKF_PACKED(n) ((n) * ((n) + 1) / 2)

/** Dimension of the dense state of the L-SLAM variants: [p, slots], plus one row and column for
 *  the heading deviation of the heading proposal while a scan is processed. */
#define LSLAM_DENSE_DIM (3 + 2 * LSLAM_MAX_ACTIVE)

/** Dimension of the 6-DoF dense state: [p (3), landmarks (3 each)], plus three rows and columns
 *  for the rotation proposal's deviation while a scan is processed. */
#define LSLAM3_DENSE_DIM (6 + 3 * LSLAM3_MAX_ACTIVE)

/** The build's capacities as one number. The library records the value it was compiled with;
 *  lslam_init(), lslam3_init() and lslam_runner_init() are macros that pass the caller's value
 *  and the caller's sizeof of the state, so that a program compiled with other capacities than
 *  the library it links (another -DLSLAM_MAX_PARTICLES, another LSLAM_USER_CONFIG) is refused with
 *  LSLAM_ERR_BUILD before the library touches a byte of it. LSLAM_LAYOUT_VERSION changes with the
 *  layout of the state structs. FNV-1a over the capacities, constant at compile time. */
#define LSLAM_LAYOUT_VERSION 12
#define LSLAM_KEY_MIX_(h, v) ((((unsigned long long)(h)) ^ (unsigned long long)(v)) * 1099511628211ull)
#define LSLAM_BUILD_KEY                                                                                   \
    ((uint32_t)(LSLAM_KEY_MIX_(LSLAM_KEY_MIX_(LSLAM_KEY_MIX_(LSLAM_KEY_MIX_(LSLAM_KEY_MIX_(LSLAM_KEY_MIX_(LSLAM_KEY_MIX_(                     \
        LSLAM_KEY_MIX_(LSLAM_KEY_MIX_(LSLAM_KEY_MIX_(LSLAM_KEY_MIX_(LSLAM_KEY_MIX_(LSLAM_KEY_MIX_(                   \
        LSLAM_KEY_MIX_(LSLAM_KEY_MIX_(LSLAM_KEY_MIX_(LSLAM_KEY_MIX_(LSLAM_KEY_MIX_(LSLAM_KEY_MIX_(                   \
        LSLAM_KEY_MIX_(LSLAM_KEY_MIX_(LSLAM_KEY_MIX_(14695981039346656037ull, LSLAM_LAYOUT_VERSION),            \
        LSLAM_MAX_PARTICLES), LSLAM_MAX_LANDMARKS), LSLAM_MAX_ACTIVE), LSLAM_MAX_TENTATIVE), LSLAM_MAX_OBS),     \
        LSLAM_MAX_BEAMS), LSLAM_MAX_CANDIDATES), LSLAM_GRID_BUCKETS), LSLAM_WITH_PAPER), LSLAM_SMOOTH_WINDOW),   \
        LSLAM_SMOOTH_OBS), LSLAM_RUNNER_ODOM), LSLAM_RUNNER_SCANS), LSLAM3_MAX_ACTIVE), LSLAM3_MAX_LANDMARKS),   \
        LSLAM3_MAX_OBS), LSLAM_PROPOSAL_STACK), LSLAM_DKF_PASS_ROWS), LSLAM_JOINT_MAX), LSLAM_JOINT_BUDGET), sizeof(void *)) >> 16))

#endif /* LSLAM_CONFIG_H */
