/* In-memory log of one drive (odometry, scans, ground truth) and its text format
 * (docs/log-format.md). Host side: allocates. */
#ifndef LSLAM_TOOLS_LOG_H
#define LSLAM_TOOLS_LOG_H

#include <stddef.h>
#include <stdint.h>

#include "lslam/lslam.h"

typedef struct {
    int64_t t_us;
    char kind; /* 'C' control, 'O' observation */
    float v_mps, u1; /* speed; steering (car) or yaw rate (rate model): meta.vehicle.motion */
    uint32_t obs_first;
    uint16_t n_obs;
    uint16_t n_beams;   /* real logs: the raw scan's beams (0: the scan has none), at raw[raw_first] */
    uint32_t raw_first;
    uint8_t has_truth;
    double tx, ty, tphi; /* true pose at t_us */
} log_event_t;

typedef struct {
    double x, y;
    uint32_t id;
} log_landmark_t;

/* a GPS fix of a real log (the reference path); valid = 0 when the outlier rule dropped it */
typedef struct {
    int64_t t_us;
    double x, y;
    uint8_t valid;
} log_fix_t;

/* what a filter needs to know about the log's vehicle and sensors */
typedef struct {
    char scenario[64];
    uint64_t seed;
    lslam_vehicle_t vehicle;
    double sigma_v, sigma_steer, sigma_range, sigma_bearing;
    double max_range, fov;
    double start_x, start_y, start_phi;
    double gate_chi2, new_chi2; /* recommended association thresholds */
    unsigned promote_hits, delete_misses; /* recommended tentative-landmark rule (0: the filter's default) */
    unsigned promote_scans, has_promote_scans; /* ... its window (has_ 0: the filter's default) */
    unsigned retire_misses; /* recommended retirement of contradicted landmarks (0: none, the default) */
    unsigned band_new_scans; /* recommended band's new landmarks: their freshness (0: off, the default) */
    double band_new_sep_m;   /* ... and least distance [m] (with band_new_scans) */
    int detector; /* what makes the raw scans features: 0 none, DETECTOR_TREES, DETECTOR_REFLECTORS */
} log_meta_t;

typedef struct {
    log_meta_t meta;
    log_event_t *ev;
    size_t n_ev, cap_ev;
    lslam_obs_t *obs;
    size_t n_obs, cap_obs;
    log_landmark_t *lm; /* true landmarks (simulated logs) */
    size_t n_lm, cap_lm;
    log_fix_t *gps; /* GPS fixes (real logs) */
    size_t n_gps, cap_gps;
    uint16_t *raw;  /* raw scan words of real logs (lslam_scan_format_t), scans' beams in order */
    size_t n_raw, cap_raw;
} drive_log_t;

void log_init(drive_log_t *g);
void log_free(drive_log_t *g);
int log_add_control(drive_log_t *g, int64_t t_us, float v, float s);
int log_add_scan(drive_log_t *g, int64_t t_us, const lslam_obs_t *obs, uint16_t n);
/* the raw words of the last scan added (the scan the features came from) */
int log_set_raw(drive_log_t *g, const uint16_t *raw, uint16_t n_beams);

enum { DETECTOR_TREES = 1, DETECTOR_REFLECTORS = 2 };
int log_add_landmark(drive_log_t *g, double x, double y, uint32_t id);
int log_add_fix(drive_log_t *g, int64_t t_us, double x, double y);
void log_set_truth(drive_log_t *g, size_t ev, double x, double y, double phi);

/* write DIR/log.txt, DIR/truth.txt, DIR/landmarks.txt; 0 on success, else prints why */
int log_write_dir(const drive_log_t *g, const char *dir);
/* read a log written by log_write_dir (DIR or DIR/log.txt); truth files are optional.
 * Errors name the file and line. 0 on success. */
int log_read_dir(drive_log_t *g, const char *path, char *err, size_t errlen);

#endif
