/* Pieces shared by the subcommands of the lslam tool. */
#ifndef LSLAM_TOOLS_COMMON_H
#define LSLAM_TOOLS_COMMON_H

#include <stdio.h>

#include "cli.h"
#include "lslam/filter3.h"
#include "dataset.h"
#include "log.h"
#include "run.h"
#include "sim.h"
#include "sim3.h"
#include "stats.h"

/* filter tuning options every running subcommand accepts */
#define FILTER_TUNING_OPTS                                                                         \
    {"active", 1, "lslam: active landmark slots K (default 16; 6-DoF 30)"},                        \
    {"window", 1, "lslam: scans a landmark stays active after its last sighting (default 20; 6-DoF 0: none)"}, \
    {"gate", 1, "association gate, chi2 2 dof, 6-DoF 3 (default: the log's recommendation)"},      \
    {"new", 1, "new-landmark threshold, chi2 2 dof, 6-DoF 3 (>= gate)"},                           \
    {"ess", 1, "resample when ESS < ess * N (default 0.75)"},                                      \
    {"known-assoc", 0, "use the landmark ids of the log or dataset (known data association)"},     \
    {"ci-split", 1, "L-SLAM: 1 = split covariance intersection at re-entry (default 1), 0 = plain"},           \
    {"proposal", 1, "L-SLAM: 1 = draw the heading (6-DoF: the rotation) from the proposal that includes the scan (default 1), 0 = from the motion model (the paper)"},     \
    {"slip", 1, "isotropic position noise of wheel slip [m^2/s] (default 0)"},               \
    {"weigh-ignored", 1, "1 = an observation in the ignore band weighs its particle like a new landmark"}, \
    {"promote", 1, "sightings that confirm a tentative landmark (1 = at once)"},                   \
    {"delete-misses", 1, "unexplained misses in view that delete a tentative landmark (0 = never; 6-DoF: needs the sensor's view, from a simulation or --view-range)"}, \
    {"weigh-misses", 1, "P: the misses in the weights - a confirmed landmark expected in view weighs log P when matched, log(1 - P) when missed; P the sensor's detection probability (0 = off; default)"}, \
    {"redetect", 1, "R, with --weigh-misses: the detection probability of a landmark not seen at the previous scan - a miss after a miss weighs log(1 - R) (a real sensor's misses persist); 0 = P (default)"}, \
    {"view-range", 1, "6-DoF: the sensor's view for --delete-misses - its range [m] (default: a simulation's, a log's '# view'; else none)"}, \
    {"view-az-deg", 1, "6-DoF: the view's full width in azimuth [deg] (default 360 or the simulation's)"}, \
    {"view-el-deg", 1, "6-DoF: the view's full height in elevation [deg] (default 180 or the simulation's)"}, \
    {"view-yaw-deg", 1, "6-DoF: the view's centre direction, its yaw about body Z from body X [deg] (default 0; 180: a sensor looking backwards)"}, \
    {"view-pitch-deg", 1, "6-DoF: ... and its pitch towards body +Z [deg] (default 0)"}, \
    {"view-margin", 1, "6-DoF: a landmark nearer than this to the view's edge or the sensor is not expected [m] (default 0.3)"}, \
    {"promote-scans", 1, "M: a tentative landmark not confirmed within M scans is deleted (0 = never)"}, \
    {"retire", 1, "a confirmed landmark (6-DoF: any) contradicted in this many scans since its last sighting is deleted - an observation near it (d^2 < --retire-chi2) went elsewhere (0 = never; default). For sensors without occlusion"}, \
    {"retire-chi2", 1, "the d^2 within which an observation counts as near a landmark for --retire (default 30)"}, \
    {"band-new", 1, "K: an observation in the ignore band of a landmark seen within the last K scans, and at least --band-sep from it, starts a (tentative) landmark - another one beside a landmark just seen (0 = off; default: the dataset's)"}, \
    {"band-sep", 1, "only beside --band-new K: the least distance between the observation and that landmark [m] (default 0.5: the detector's resolution)"}, \
    {"cond", 1, "L-SLAM: 1 = condition the translation on the sampled heading increment (default 1)"}, \
    {"max-updates", 1, "matched observations each particle updates with per scan, the likeliest first (0 = all; default 0)"}, \
    {"standstill", 1, "a control with |speed| at most this [m/s] (rate model: and |yaw rate| at most --standstill-rate) is the vehicle standing: no motion, no noise (0 = off; default)"}, \
    {"standstill-rate", 1, "rate model: the |yaw rate| [rad/s] a standing robot's odometry may report (default 0)"}, \
    {"sampled-assoc", 1, "L-SLAM, unknown association: 1 = rank each particle's candidates at a position drawn from its filter (default: planar 0, 6-DoF 1)"}, \
    {"joint", 1, "L-SLAM, unknown association: the joint compatibility search chooses a scan's pairings - 0 off (default), 1 where the scan is ambiguous, 2 every scan"}, \
    {"revisit", 1, "6-DoF, unknown association: K > 0 registers the young landmarks seen against the old map when K of them agree on one offset (the revisit registration; 0 = off, default)"}

/* options of the real datasets (run --dataset, bench --scenario victoria-park|car-park) */
#define DATASET_OPTS                                                                               \
    {"data", 1, "data root holding victoria_park/ and car_park/ (default $LSLAM_DATA, else data/)"}, \
    {"detections", 1, "victoria-park: auto (raw laser through the core detector where it exists, the "  \
                      "reference detections elsewhere; default), reference, raw"},                \
    {"laser", 1, "victoria-park: raw scans file 'idx t_ms raw1..raw361' replacing the first-2000 one"}, \
    {"duration", 1, "keep only the first S seconds of the dataset"},                               \
    {"max-range", 1, "detections beyond this range [m] are not used (victoria-park 40, car-park 30)"},               \
    {"steer-cal", 1, "steering calibration 'SCALE,OFFSET_RAD': steering = SCALE * logged + OFFSET"}, \
    {"noise-v", 1, "dataset: the filter's speed noise std [m/s] (default: the dataset's)"},       \
    {"noise-steer-deg", 1, "dataset: the filter's steering noise std [deg]"},                     \
    {"noise-range", 1, "dataset: the filter's range noise std [m]"},                              \
    {"noise-bearing-deg", 1, "dataset: the filter's bearing noise std [deg]"}

/* the simulated planar drive's options (sim, bench): noise, length, and the laser and odometry
 * rates, so that a scenario can be run as another project's drive (docs/simulator.md) */
#define SIM_DRIVE_OPTS                                                                             \
    {"sigma-v", 1, "speed noise std [m/s] of the simulated drive (default: the scenario's)"},     \
    {"sigma-steer-deg", 1, "steering noise std [deg] (planar-diffdrive: yaw rate [deg/s]; default: the scenario's)"}, \
    {"laps", 1, "laps of the route (default 2)"},                                                  \
    {"fov-deg", 1, "the simulated laser's field of view [deg], centred ahead (default: the scenario's)"}, \
    {"laser-range", 1, "the simulated laser's range [m] (default: the scenario's)"},               \
    {"odometry-per-scan", 1, "odometry samples per laser scan (default: the scenario's; the odometry rate stays)"}, \
    {"clutter", 1, "false detections per scan, Poisson mean, uniform in the field of view (default: the scenario's; 0 off)"}, \
    {"p-detect", 1, "probability that a landmark in view is detected (default: the scenario's; 1 always)"}, \
    {"miss-persist", 1, "with --p-detect: probability that a landmark missed at the previous scan is missed again - a real sensor's misses persist (0: independent; default)"}, \
    {"outliers", 1, "'P,K': with probability P an observation's error is K x its sigma (default: the scenario's; 0,0 off)"}, \
    {"noise-corr-s", 1, "correlation time [s] of the observation errors, AR(1) per landmark (0: white)"}, \
    {"stop-s", 1, "the vehicle stands still this long at every waypoint [s] (0: never)"}, \
    {"odo-bias", 1, "'V,U': what the odometry reports while the vehicle stands [m/s, deg/s or deg of steering]"}

/* the names of SIM_DRIVE_OPTS, NULL-terminated (a 6-DoF scenario refuses them but the
 * impairments: sim_impair_opt) */
extern const char *const sim_drive_opt_names[];
/* 1 when SIM_DRIVE_OPTS' option `name` is one of the impairments a 6-DoF scenario takes too
 * (clutter, p-detect, miss-persist, outliers) */
int sim_impair_opt(const char *name);
/* the impairments of SIM_DRIVE_OPTS for a 6-DoF scenario (imp zeroed first); every other drive
 * option refused by name (for scenario sc); -1 on a refusal or a bad value (printed) */
int apply_sim3_drive(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, const char *sc,
                     sim3_impair_t *imp);

/* apply SIM_DRIVE_OPTS to c; -1 on a bad value (printed) */
int apply_sim_drive(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, sim_config_t *c);

/* smoothing of the final best particle's lineage (run, bench) */
#define SMOOTH_OPTS                                                                                \
    {"smooth", 0, "also smooth the final best particle's lineage: the L-SLAM Kalman smoother given its headings, and a nonlinear batch reference (host only)"}, \
    {"batch-noise", 1, "batch reference: observation noise 'RANGE_M,BEARING_DEG' (default: the filter's)"}

/* apply SMOOTH_OPTS to o; -1 on a bad value */
int apply_smooth(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, run_opts_t *o);

/* load dataset `name` with the DATASET_OPTS of v; prints the error; 0 on success, -2 for a bad
 * option value (exit status 2), -1 for bad or missing data (exit status 1) */
int load_dataset(const char *cmd, const char *name, const cli_vals_t *v, const cli_opt_t *spec, size_t n,
                 drive_log_t *g, dataset_info_t *info);
/* one line describing a loaded dataset */
void print_dataset_info(FILE *fp, const char *name, const dataset_info_t *info);

/* apply FILTER_TUNING_OPTS to p; -1 on a bad value */
int apply_tuning(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, lslam_params_t *p);

/* the tuning options the 6-DoF filter takes (--active, --window: its bounded variant;
 * --max-updates), NULL-terminated names; apply_tuning3 sets them in p, -1 on a bad value */
extern const char *const tuning3_opt_names[];
int apply_tuning3(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, lslam3_params_t *p);

/* a heap-allocated filter (the struct is large) */
lslam_filter_t *filter_alloc(void);

/* JSON helpers: numbers (NaN/inf as null) */
void json_num(FILE *fp, double v);
/* a run's map and association against the truth (eval_assoc_t; both dimensions): two lines */
void eval_assoc_print(FILE *fp, size_t landmarks, size_t true_lm, double ospa, const eval_assoc_t *a);
/* its JSON fields: ', "association_right": .., "clutter_used": .., "map_copies": .., "map_false": ..' */
void json_assoc(FILE *fp, const eval_assoc_t *a);
/* ', "key": v' */
void json_field(FILE *fp, const char *key, double v);

/* write the picture of a run: truth, estimate, dead reckoning, true and estimated landmarks */
int plot_run(const char *file, const char *title, const drive_log_t *g, const run_result_t *r);

/* print the summary of one run; JSON object of one run (bench schema + steps, landmarks) */
void print_run_summary(FILE *fp, const char *filter, unsigned particles, const run_result_t *r, double dr_err);
void json_run(FILE *fp, const char *filter, unsigned particles, const run_result_t *r, double dr_err);

/* lslam-exact keeps every landmark of a particle in its dense filter: it is the exact filter only
 * while each has a slot. The landmarks it could not hold (frozen or dropped: dense_full +
 * pool_full); 0 for every other kind */
uint32_t exact_lost(lslam_filter_kind_t kind, uint32_t pool_full, uint32_t dense_full);
/* the loud refusal of a run whose lslam-exact was not exact: says what (runs of how many, if
 * runs > 1), how many landmarks had no room in how many slots, and how to get room; returns 1 */
int exact_refuse(const char *cmd, int dof, const char *what, uint32_t lost, size_t bad_runs, size_t runs);

int cmd_bench(int argc, char **argv);

#endif
