/* Evaluation of a run on real data against GPS and surveyed landmarks (docs/datasets.md). */
#ifndef LSLAM_TOOLS_EVAL_H
#define LSLAM_TOOLS_EVAL_H

#include <stddef.h>
#include <stdint.h>

#include "log.h"
#include "ospa.h" /* the maps' metric: eval_ospa, eval_ospa_d */

/* a path is not interpolated across a gap longer than this between its samples (the smoothers'
 * nodes are the scans with observations: Car Park has 3.85 s / 9.6 m between two); the GPS fixes
 * inside such a gap are left out and counted */
#define EVAL_MAX_GAP_US ((int64_t)1000000)

/* the raw error a path has settled below (a global start's convergence) */
#define EVAL_SETTLED_M 1.0

typedef struct {
    size_t n;               /* GPS fixes used (valid, inside the estimate's time span, not in a gap) */
    size_t left_out;        /* valid fixes inside the span that fell in a gap longer than max_gap_us */
    double raw_mean, raw_max, raw_final;             /* |estimate - GPS|, no alignment */
    double raw_settled_s;   /* the time from the path's start after which the raw error stays below
                               EVAL_SETTLED_M (0: from the start; NaN: not below it at the end) */
    double aligned_mean, aligned_max, aligned_final; /* after the rigid fit of the whole path */
    double aligned_std, aligned_median, aligned_p90;  /* over the fixes (sample std) */
    double R[4], t[2];      /* that fit: GPS ~ R estimate + t */
} eval_path_t;

/* the estimate path (t[i], xy[i][0..1], stride 3) linearly interpolated at the valid GPS fix
 * times inside [t[0], t[n-1]], except in a gap of more than max_gap_us between two samples (those
 * fixes counted in left_out); rigid alignment by Eigen::umeyama. 0 on success, -1 when fewer than 3
 * fixes overlap the path. */
int eval_path_gps(const log_fix_t *gps, size_t n_gps, const int64_t *t, const double (*xy)[3], size_t n,
                  int64_t max_gap_us, eval_path_t *e);

/* map error: each true landmark to the nearest estimated one after x -> R x + t; the mean over
 * those within gate_m (*matched of n_lm). NaN when none matched. */
double eval_map(const log_landmark_t *lm, size_t n_lm, const double (*map)[2], size_t n_map, const double R[4],
                const double t[2], double gate_m, size_t *matched);

#endif
