/* Replay of a drive log through the core, exactly the firmware's calls, with evaluation
 * against ground truth (when the log has it) and timing per observation step. */
#ifndef LSLAM_TOOLS_RUN_H
#define LSLAM_TOOLS_RUN_H

#include <stdio.h>

#include "eval.h"
#include "trace.h"
#include "log.h"
#include "mapfile.h"

typedef struct {
    lslam_params_t prm;
    uint64_t seed;
    int heading_oracle; /* give the filter the true heading at every event (tests) */
    FILE *trajectory;   /* TUM lines "t x y z qx qy qz qw" (optional) */
    FILE *trace;        /* one line a scan: the particle set after it (eval_trace_line; optional) */
    int smooth;         /* also smooth the final best particle's lineage (tools/smooth.h) */
    FILE *smoothed_trajectory; /* TUM lines of the smoothed path (optional, with smooth) */
    FILE *batch_trajectory;    /* TUM lines of the batch solution (optional, with smooth) */
    double batch_sigma_range_m, batch_sigma_bearing_rad; /* batch observation noise (0: the filter's) */
    const keep_opts_t *keep;  /* a map, a global start, checkpoints, a resume (tools/mapfile.h), or NULL */
} run_opts_t;

typedef struct {
    size_t steps;       /* observation steps */
    double *step_ms;    /* time per observation step (controls since the last scan + the scan) */
    int has_truth;      /* the log gave a true pose at some scan (simulated logs with truth.txt) */
    double pos_err_mean; /* mean over observation steps of |estimate - truth| */
    /* logs with truth: over the steps with a true pose only; the heading's error; the error after
     * the rigid alignment of the path to the truth (a start-pose offset taken out) */
    double heading_err_mean_deg, heading_err_max_deg;
    double pos_err_aligned_mean;
    size_t repeated;     /* records the runner dropped as the same sample again (counted, the run goes on) */
    double pos_err_max;
    double pos_err_final;
    double nees_mean;   /* robot position NEES (2 dof) with the mixture covariance */
    double nees_median; /* its median over the scans (robust to the steps where FastSLAM's
                           particles have just collapsed onto one) */
    size_t nees_n;
    double feat_err_mean; /* best particle: true observed landmarks to the nearest estimate */
    double feat_err_aligned_mean; /* the same with the path's alignment to the truth applied to the map */
    size_t feat_aligned_matched;
    int truth_aligned;    /* align_R, align_t hold the path's fit to the truth (logs with truth) */
    /* simulated logs (the truth knows each observation's landmark): the heaviest particle's
     * association at every scan and its map's copies and false landmarks (eval_association), the
     * map's OSPA (c = 1 m, p = 2) against the true landmarks it observed */
    eval_assoc_t assoc;
    double ospa_m;
    size_t feat_matched, feat_missing;
    double resample_pct;
    size_t landmarks;   /* landmarks of the best particle at the end */
    size_t true_landmarks; /* the log's true (or surveyed) landmarks, 0 when it has none */
    double total_s;     /* CPU time of all filter calls */
    lslam_counters_t cnt;
    int64_t *t_us;      /* time of every observation step */
    double (*est)[3];   /* estimate at every observation step */
    double (*tru)[3];
    size_t n_traj;
    double (*map)[2];   /* best particle's map at the end */
    size_t n_map;
    /* real logs (GPS reference): pos_err_* are then the aligned errors against GPS */
    int has_gps;
    size_t gps_used;
    double pos_err_raw_mean, pos_err_raw_max, pos_err_raw_final; /* against GPS, not aligned */
    double pos_err_raw_settled_s; /* the raw error below EVAL_SETTLED_M from then on (NaN: never) */
    double pos_err_std, pos_err_median, pos_err_p90; /* aligned, over the GPS fixes */
    double align_R[4], align_t[2]; /* GPS ~ R estimate + t */
    double map_err_mean;           /* surveyed landmarks to the aligned best map (NaN: none) */
    size_t map_matched, map_total;
    /* smoothing of the best particle's lineage (opts.smooth): errors as pos_err_* (aligned
     * against GPS on real logs, against truth otherwise), of the smoothed path and of the
     * lineage's own filtered positions */
    int smoothed;
    char smooth_err[200]; /* smoothing asked for and failed: why (the online results stand) */
    double sm_err_mean, sm_err_raw_mean, sm_err_max;
    double lin_err_mean, lin_err_raw_mean;
    double sm_map_err_mean; /* real logs with surveyed landmarks: not computed (NaN) */
    size_t sm_nodes, sm_obs, sm_landmarks;
    size_t sm_gaps;                      /* gaps of more than EVAL_MAX_GAP_US between the nodes */
    size_t sm_gps_used, sm_gps_left_out; /* GPS fixes the smoothed figures used, and left out in gaps */
    double sm_solve_s;
    double sm_end_gap; /* |smoothed - lineage filtered| at the last node: 0 up to rounding and the
                          proposal's linearisation for lslam-exact (the smoother's model is the
                          filter's); larger for lslam (frozen landmarks, covariance intersection) */
    /* the nonlinear batch solution of the same association (headings re-estimated too) */
    double bt_err_mean, bt_err_raw_mean, bt_s;
    double bt_err_median, bt_err_p90; /* real logs: aligned, over the GPS fixes */
    double (*bt_path)[3]; /* the batch path (x, y, phi) at the smoother's nodes, n_bt of them, a NaN
                             row between two nodes more than EVAL_MAX_GAP_US apart (the picture) */
    size_t n_bt;
    int bt_iterations;
    size_t bt_downweighted;
    float p_detect, p_redetect; /* the misses in the weights, as the filter had them (0: off) */
    uint8_t band_new_scans;     /* the band's new landmarks, as the filter had them (0: off) */
    float band_new_sep_m;
    char err[256];
} run_result_t;

/* run one filter over g; f is caller memory (reused across runs). 0 on success. */
int run_filter(const drive_log_t *g, const run_opts_t *o, lslam_filter_t *f, run_result_t *r);
void run_result_free(run_result_t *r);
/* the landmarks of a particle's map: the confirmed ones (the tentative candidates are not the map) */
uint16_t run_map_count(const lslam_filter_t *f, uint16_t particle);
/* dead reckoning with the logged controls (no noise): mean position error over scans */
double run_dead_reckoning(const drive_log_t *g, double (**path)[3], size_t *n_path);

/* dead reckoning of a real log against its GPS: raw and aligned mean errors (NaN without GPS) */
void run_dead_reckoning_gps(const drive_log_t *g, double *raw_mean, double *aligned_mean);
/* "parameter vehicle.L_m = 0.05 is out of its range (0.1, any]" for a refused parameter set, or
 * the status text when the parameters are not the reason; writes at most n bytes */
void describe_params_error(char *buf, size_t n, const lslam_params_t *prm, lslam_status_t st);

/* fill params for a log: its car, noise and association recommendations */
void run_params_for_log(const drive_log_t *g, lslam_filter_kind_t kind, uint16_t particles, lslam_params_t *p);

/* `run --trace`'s line after a scan of the planar filter f (np particles; eval_trace_line): the
 * report's counts, the set's survivors, the weighted RMS of the particles' headings about phi
 * (the estimate's, each difference wrapped to (-pi, pi]), nees (NaN: no truth) */
void run_trace_line(FILE *fp, const lslam_filter_t *f, uint16_t np, int64_t t_us, const lslam_step_report_t *rep,
                    float phi, double nees, const trace_buf_t *b);

#endif
