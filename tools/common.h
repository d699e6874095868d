/* Pieces shared by the subcommands of the lslam tool. */
#ifndef LSLAM_TOOLS_COMMON_H
#define LSLAM_TOOLS_COMMON_H

#include <stdio.h>

#include "cli.h"
#include "log.h"
#include "run.h"
#include "sim.h"
#include "stats.h"

/* filter tuning options every running subcommand accepts */
#define FILTER_TUNING_OPTS                                                                         \
    {"active", 1, "lslam: active landmark slots K (default 16)"},                                  \
    {"window", 1, "lslam: scans a landmark stays active after its last sighting (default 5)"},     \
    {"gate", 1, "association gate, chi2 2 dof (default: the log's recommendation)"},              \
    {"new", 1, "new-landmark threshold, chi2 2 dof (>= gate)"},                                    \
    {"ess", 1, "resample when ESS < ess * N (default 0.75)"},                                      \
    {"known-assoc", 0, "use the landmark ids of the log (known data association)"},                \
    {"ci-split", 1, "L-SLAM: 1 = split covariance intersection at re-entry (default 1), 0 = plain"},           \
    {"proposal", 1, "L-SLAM: 1 = draw the heading from the proposal that includes the scan (default 1), 0 = from the motion model (the paper)"},     \
    {"cond", 1, "L-SLAM: 1 = condition the translation on the sampled heading increment (default 1)"}

/* apply FILTER_TUNING_OPTS to p; -1 on a bad value */
int apply_tuning(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, lslam_params_t *p);

/* a heap-allocated filter (the struct is large) */
lslam_filter_t *filter_alloc(void);

/* JSON helpers: numbers (NaN/inf as null) */
void json_num(FILE *fp, double v);

/* write the picture of a run: truth, estimate, dead reckoning, true and estimated landmarks */
int plot_run(const char *file, const char *title, const drive_log_t *g, const run_result_t *r);

/* print the summary of one run; JSON object of one run (bench schema + steps, landmarks) */
void print_run_summary(FILE *fp, const char *filter, unsigned particles, const run_result_t *r, double dr_err);
void json_run(FILE *fp, const char *filter, unsigned particles, const run_result_t *r, double dr_err);

int cmd_bench(int argc, char **argv);

#endif
