/* Readers of the real planar datasets (ACFR Victoria Park, ACFR Car Park) into a drive log, with
 * the features extracted by the core's detectors (lslam/detect.h), exactly as onboard.
 * Host side: allocates; every malformed line is refused with FILE:LINE. docs/datasets.md. */
#ifndef LSLAM_TOOLS_DATASET_H
#define LSLAM_TOOLS_DATASET_H

#include <stddef.h>
#include <stdio.h>

#include "log.h"

typedef enum {
    DETECT_AUTO = 0, /* raw laser through the core detector where it exists, reference detections elsewhere */
    DETECT_REFERENCE = 1, /* Victoria Park: the published detections for every scan */
    DETECT_RAW = 2        /* only scans with raw laser (Victoria Park: the first 2000) */
} detect_source_t;

typedef struct {
    const char *root;      /* data root (holds victoria_park/, car_park/); NULL: conf_data_root() */
    const char *laser;     /* Victoria Park: raw scans file replacing the first-2000 one ("idx t_ms raw1..raw361") */
    detect_source_t source;
    double duration_s;     /* > 0: keep only the first duration_s seconds of the run */
    double max_range_m;    /* > 0: the filter's detection range limit (default: the dataset's) */
    int steer_cal;         /* steering calibration: 0 = the dataset's default, 1 = as logged, 2 = custom */
    double steer_scale, steer_offset_rad; /* custom: steering = scale * logged + offset */
} dataset_opts_t;

typedef struct {
    size_t controls, scans, scans_raw, scans_reference;
    size_t features_raw, features_reference;
    size_t features_dropped; /* beyond LSLAM_MAX_OBS in one scan: not given to the filter */
    size_t gps_fixes, gps_dropped, gps_outside; /* outside: before the first or after the last event */
    double start_fit_m; /* rms of the start-pose fit (DR against the first metres of GPS) */
    size_t start_fit_fixes;
    double duration_s;
} dataset_info_t;

/* 1 when name is a dataset scenario (victoria-park, car-park) */
int dataset_is(const char *name);
/* load dataset `name` into g (log_init done here). 0 on success, else err says why. */
int dataset_load(const char *name, const dataset_opts_t *o, drive_log_t *g, dataset_info_t *info, char *err,
                 size_t errlen);

/* the GPS outlier rule (docs/datasets.md): marks fixes farther than gate_m from a robust local
 * line fit over +-half_window_s as invalid; returns how many were dropped */
size_t dataset_gps_outliers(log_fix_t *fix, size_t n, double half_window_s, double gate_m);

/* the second GPS rule: a valid fix is dropped when it lies farther than gate_m from the dead
 * reckoning of +-half_window_s rigidly fitted (robustly, without the fix) to the other valid
 * fixes of the window: it catches the short offsets of a failing receiver that a smooth fit of
 * the GPS track alone follows. Returns how many were dropped. */
size_t dataset_gps_dr_check(drive_log_t *g, double half_window_s, double gate_m);

/* dead reckoning from pose0 with the log's controls (no noise), position at time t_us of each
 * entry of times (sorted); out[i] = {x, y, phi} */
void dataset_dead_reckoning(const drive_log_t *g, const double pose0[3], const int64_t *times, size_t n,
                            double (*out)[3]);

/* the core's tree detector on the raw Victoria Park scans against the reference detections of
 * the same scans: a reference tree is found when a detection of the same scan lies within
 * tol_range_m and tol_bearing_rad (one-to-one, nearest first) */
typedef struct {
    size_t scans, reference, detected, found, extra;
    double max_range_diff, max_bearing_diff, max_size_diff; /* over the found pairs */
} detector_check_t;
int dataset_detector_check(const char *root, size_t max_scans, double tol_range_m, double tol_bearing_rad,
                           detector_check_t *c, FILE *extras, char *err, size_t errlen);

#endif
