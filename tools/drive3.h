/* A recorded or simulated 6-DoF drive (controls, scans, truth) and the one run of the 6-DoF
 * filter over it that every 3-D command uses: the Starry Night dataset (starry.c) and the 3-D
 * simulator (sim3.c) both fill a drive3_t, and `lslam run` and `lslam bench` both call
 * drive3_run. Host side: allocates. */
#ifndef LSLAM_TOOLS_DRIVE3_H
#define LSLAM_TOOLS_DRIVE3_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "lslam/filter3.h"
#include "keep.h"
#include "ospa.h"
#include "trace.h"

#define DRIVE3_NO_LOOP ((size_t)-1)

typedef struct {
    uint32_t motion;      /* lslam3_motion_t of the controls */
    size_t n;             /* steps */
    int64_t *t_us;        /* per step */
    float (*u)[6];        /* per step, held until the next: airplane {v, wx, wy}, rigid {vx vy vz wx wy wz} */
    double (*p)[3];       /* per step: true position */
    double (*R)[9];       /* per step: true rotation, body to world (row-major) */
    uint32_t *first;      /* per step: its observations at obs[first .. first + count) */
    uint16_t *count;
    lslam3_point_t *pts;  /* point observations (body frame, covariance), or NULL */
    lslam3_obs_t *sph;    /* range-azimuth-elevation observations, or NULL */
    size_t n_obs, obs_cap;
    double (*lm)[3];      /* true landmarks; an observation's id is its index + 1 */
    size_t n_lm;
    size_t loop_step;     /* the step at which the loop closes, DRIVE3_NO_LOOP without a loop */
    int has_truth;        /* 0: a recorded drive without truth (p, R unused; errors not scored) */
    double start_p[3];    /* the known start pose (the truth's first when there is one) */
    double start_R[9];
} drive3_t;

/* steps and landmark arrays for n steps and n_lm landmarks, an observation array of obs_cap
 * (points when points != 0, else spherical); zeroed, has_truth set; 0, or -1 (out of memory,
 * all freed) */
int drive3_alloc(drive3_t *d, size_t n, size_t n_lm, size_t obs_cap, int points);
void drive3_free(drive3_t *d);
/* append one observation to step k (steps in order); 0, or -1 when full or past LSLAM3_MAX_OBS */
int drive3_push_point(drive3_t *d, size_t k, const lslam3_point_t *o);
int drive3_push_sph(drive3_t *d, size_t k, const lslam3_obs_t *o);

typedef struct {
    double pos_err_mean, pos_err_final;         /* the filter's estimate against the truth [m] */
    double rot_err_mean_deg, rot_err_final_deg; /* its rotation's angle from the truth's */
    double dr_pos_err_mean, dr_pos_err_final;   /* dead reckoning with the core's motion model */
    double dr_rot_err_mean_deg;
    double loop_closure_error_m; /* position error at d->loop_step (NaN without a loop) */
    double ms_median, ms_p99, ms_max;           /* time per step (control + scan) */
    double resample_share;                      /* resamplings per scan */
    double nees_mean, nees_median; /* position NEES against the truth (3 expected), the mixture covariance */
    uint32_t true_landmarks;       /* the true landmarks observed at least once (with truth; else 0) */
    double map_ospa_m;             /* the heaviest particle's map against them: OSPA, c 1 m, p 2 (NaN: none) */
    eval_assoc_t assoc;            /* the heaviest particle's association at every scan and its map's
                                      copies and false landmarks against the truth's ids
                                      (eval_association; shares NaN without them) */
    size_t steps, scans;
    uint32_t landmarks, resamples, pool_full; /* landmarks: of the heaviest particle */
    uint32_t numeric_faults, psd_repairs;     /* the core's counters at the end */
    uint32_t capped;                          /* matched observations left out by max_updates */
    uint32_t unmapped;                        /* localising: observations no landmark explained */
    uint32_t joint_runs, joint_unpaired, joint_cut; /* the joint compatibility search's counters */
    uint32_t retired;                         /* landmarks deleted as contradicted (retire_misses) */
    uint32_t band_started;                    /* band points started as landmarks (band_new_scans) */
    uint32_t revisits, revisit_refused;       /* the revisit registration's counters */
    uint32_t promoted, deleted;               /* tentative landmarks confirmed / deleted unconfirmed */
} drive3_result_t;

/* the 6-DoF filter with parameters prm (prm->motion must be d->motion) from the start pose;
 * trajectory (may be NULL): TUM lines "t x y z qx qy qz qw"; without truth every error is NaN.
 * 0, or -1 with err */
int drive3_run(const drive3_t *d, const lslam3_params_t *prm, uint64_t seed, FILE *trajectory, drive3_result_t *res,
               char *err, size_t errlen);

/* what drive3_run_traced also returns: the estimate's position at every step (est: d->n rows,
 * the caller's; may be NULL) and the heaviest particle's map at the end (map: map_cap rows, the
 * caller's; n_map set) */
typedef struct {
    double (*est)[3];
    double (*map)[3];
    size_t map_cap, n_map;
    unsigned particles; /* for the pictures' titles (set by the caller) */
    FILE *steps;        /* --trace: one line a scan, the particle set after it (eval_trace_line; may be NULL) */
} drive3_trace_t;

/* `run --trace`'s line after a scan of the 6-DoF filter f (np particles; eval_trace_line): the
 * report's counts, the set's survivors, the weighted RMS of the angle between each particle's
 * rotation and R (the estimate's), nees (NaN: no truth); b: np of scratch (trace_buf_alloc) */
void drive3_trace_step(FILE *fp, const lslam3_filter_t *f, uint16_t np, int64_t t_us, const lslam_step_report_t *rep,
                       const float R[9], double nees, const trace_buf_t *b);

/* keep (may be NULL): a map to start on (--map; prm->localise for no new landmarks), a global
 * start (--spread), the run's checkpoint every N-th scan (--checkpoint-every), a resume from one
 * (--resume: the drive after its step; the errors scored over the steps run), the map saved at the
 * end (--save-map); rotation_oracle: every control given with the true rotation
 * (lslam3_control_aided; --heading-oracle: what the linear part does alone) */
int drive3_run_traced(const drive3_t *d, const lslam3_params_t *prm, uint64_t seed, const keep_opts_t *keep,
                      int rotation_oracle, FILE *trajectory, drive3_result_t *res, drive3_trace_t *trace, char *err,
                      size_t errlen);

/* the angle [deg] of the rotation between float R and double Rt */
double drive3_rot_err_deg(const float R[9], const double Rt[9]);
/* one TUM line "t x y z qx qy qz qw" of (p, R) */
void drive3_tum(FILE *fp, int64_t t_us, const float p[3], const float R[9]);

/* the drive as the 6-DoF firmware test image reads it (ports/cortex-m4/qemu/replay3_main.c),
 * little-endian: "LSEV3", uint32 motion, uint32 kind (0 spherical, 1 points), float32 x 24: the
 * start position (3) and rotation (9, row-major), prm's sigma_v (3), sigma_w (3), sigma_range,
 * sigma_az, sigma_el, max_obs_range_m, gate_chi2, new_chi2; then per step int64 t_us, float32
 * u[6], uint16 n and n observations (spherical: range, azimuth, elevation; points: z[3], Q[6]),
 * ids left out (unknown association). 0, or -1 with err */
int drive3_write_events(const drive3_t *d, const lslam3_params_t *prm, const char *path, char *err, size_t errlen);

#endif
