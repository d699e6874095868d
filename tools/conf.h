/* The configuration files of data/: "key = value" lines, '#' comments, units in the key names
 * (docs/configuration.md). Every value is checked against its range and every key must be
 * known; an error names FILE:LINE. Host side: allocates. */
#ifndef LSLAM_TOOLS_CONF_H
#define LSLAM_TOOLS_CONF_H

#include <stddef.h>
#include <stdio.h>

#include "log.h"
#include "lslam/filter3.h"

typedef struct {
    char key[64];
    char val[128];
    unsigned line;
    int used;
} conf_item_t;

typedef struct {
    char path[600];
    conf_item_t *it;
    size_t n;
    const char *asked[96]; /* the keys looked up (string constants), for the slips' suggestions */
    size_t n_asked;
} conf_t;

/* read a file; 0, or -1 with err "FILE:LINE: why" (syntax, a repeated key, a line too long) */
int conf_read(conf_t *c, const char *path, char *err, size_t n);
/* the same from a text in memory (a configuration carried in a log), named `label` in errors */
int conf_read_text(conf_t *c, const char *label, const char *text, char *err, size_t n);
/* 1 when the file sets key (without marking it used) */
int conf_has(const conf_t *c, const char *key);
/* err for a required key that is absent: "FILE:LINE: unknown key 'x': did you mean 'key'?" when
 * a key of the file no look-up used is a slip of it (2 edits at most), else "FILE: 'key' is
 * missing"; `what` follows (may be "") */
void conf_missing(const conf_t *c, const char *key, const char *what, char *err, size_t n);
/* --config's one meaning: a NAME (DIR/NAME.conf of conf_dir()) or a FILE (a path: it holds a '/'
 * or ends in .conf); 0, or -1 when the path does not fit cap */
int conf_resolve(const char *arg, char *path, size_t cap);
void conf_free(conf_t *c);

/* typed look-ups: 0 (found and valid, *out set), 1 (absent; *out untouched), -1 (err says
 * FILE:LINE: key = value and the range) */
int conf_f64(conf_t *c, const char *key, double lo, double hi, double *out, char *err, size_t n);
int conf_uint(conf_t *c, const char *key, unsigned lo, unsigned hi, unsigned *out, char *err, size_t n);
int conf_str(conf_t *c, const char *key, const char **out);
/* as conf_f64, an absent key an error too */
int conf_need_f64(conf_t *c, const char *key, double lo, double hi, double *out, char *err, size_t n);

/* -1 with "FILE:LINE: unknown key 'x'" when a key was never looked up; 0 otherwise */
int conf_check_unused(const conf_t *c, char *err, size_t n);

/* the folder of the configuration files: $LSLAM_CONFIG_DIR, else the build's data/ folder */
const char *conf_dir(void);
/* the folder that holds the downloaded datasets (victoria_park/, car_park/, sim_maps/ ...):
 * $LSLAM_DATA, else the configuration folder (data/; docs/datasets.md) */
const char *conf_data_root(void);

/* the settings of a dataset from DIR/NAME.conf and the vehicle file it names
 * (DIR/vehicles/VEHICLE.conf) into m: car, noise, range, field of view, association and
 * tentative-landmark rules; *start_fit_m: how far the start-pose fit follows the GPS */
int conf_dataset(const char *name, log_meta_t *m, double *start_fit_m, char *err, size_t n);

/* the live process's one file: the dataset file's settings (vehicle, detector, noise, range,
 * association), the filter, the start pose, the CAN interface, LCM and its channels, the rate, GPIO
 * (docs/configuration.md) */
typedef struct {
    log_meta_t meta;
    char filter[32];
    unsigned particles;
    unsigned max_updates;      /* matched observations a particle updates with per scan (0: all) */
    unsigned joint_compat;     /* L-SLAM: the joint compatibility search (0 off, 1 ambiguous scans, 2 every scan) */
    uint64_t seed;
    double start[3];           /* x, y [m], heading [rad] */
    char can_interface[32];    /* "": no CAN */
    char lcm_url[256];         /* "": LCM's default */
    char lidar_channel[64], features_channel[64], pose_channel[64], map_channel[64], status_channel[64];
    unsigned window_ms;        /* the runner's latency window */
    unsigned period_ms;        /* 0: a step (and a pose) per scan; else one every period_ms */
    unsigned scan_period_ms;   /* the sensor's scan period: the step budget when period_ms is 0 */
    unsigned map_every;        /* publish the map every N steps */
    unsigned sensor_timeout_ms; /* a sensor silent for longer is reported (0: never) */
    char drive_channel[64];    /* the drive's settings (drive_t), published once at the start */
    char gpio_chip[64];        /* "": no GPIO */
    char map_file[512];        /* a map file (docs/maps.md); "": none */
    unsigned map_at_start;     /* 1: start on map_file when it exists */
    unsigned map_at_exit;      /* 1: write the best particle's map to map_file at exit (SIGTERM) */
    char map_in_channel[64];   /* "": none; else wait at start for a map_t there and start on it */
    unsigned map_wait_ms;      /* how long to wait for it */
    char checkpoint_file[512]; /* the filter's checkpoint (docs/maps.md); "": none */
    unsigned checkpoint_every; /* write it every N scans (0: at exit only) */
    unsigned resume;           /* 1: start from checkpoint_file when it exists */
    unsigned localise;         /* planar: 1: no new landmarks (dof 6: the parameter localise) */
    int gpio_step_line, gpio_trigger_line; /* -1: none */
    /* dof = 6: the 6-DoF filter; its controls and scans come over LCM (no CAN, no laser detector) */
    unsigned dof;              /* 2 or 6 */
    lslam3_params_t prm3;      /* dof 6: every parameter (the file's NAME = VALUE; filter, particles, max_updates) */
    float start_p[3], start_R[9]; /* dof 6: the start (start_x_m .. start_z_m, heading, pitch, roll) */
    char controls3_channel[64], features3d_channel[64], points3d_channel[64];
} live_conf_t;
int conf_live(const char *path, live_conf_t *lc, char *err, size_t n);
/* the same from a text (a drive_t's configuration), named `label` in errors */
int conf_live_text(const char *label, const char *text, live_conf_t *lc, char *err, size_t n);
/* a dataset's file (it has start_fit_m: the live process's defaults for the rest) or the live
 * process's file, whichever `path` is (*is_dataset says); replay takes either */
int conf_any(const char *path, live_conf_t *lc, int *is_dataset, char *err, size_t n);
/* the settings of a drive as the lines of a live file (the vehicle inline, the association as
 * prm has it, the start pose [m, m, rad]): what convert and live record in the LCM log
 * (lslam_msg.drive_t) so that replay runs the drive as it was run; 0, or -1 on a write error */
int conf_write_drive(FILE *fp, const log_meta_t *m, const lslam_params_t *prm, const double start[3]);

/* "parameter vehicle.L_m = 0.05: must be in [0.1, ...]" for a parameter check's answer (planar or
 * 6-DoF); the status's name when why is NULL or names no field; writes at most n bytes */
void describe_param_error(char *buf, size_t n, const lslam_param_error_t *why, lslam_status_t st);

#endif
