/* The configuration files of data/: "key = value" lines, '#' comments, units in the key names
 * (docs/configuration.md). Every value is checked against its range and every key must be
 * known; an error names FILE:LINE. Host side: allocates. */
#ifndef LSLAM_TOOLS_CONF_H
#define LSLAM_TOOLS_CONF_H

#include <stddef.h>

#include "log.h"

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
} conf_t;

/* read a file; 0, or -1 with err "FILE:LINE: why" (syntax, a repeated key, a line too long) */
int conf_read(conf_t *c, const char *path, char *err, size_t n);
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
    uint64_t seed;
    double start[3];           /* x, y [m], heading [rad] */
    char can_interface[32];    /* "": no CAN */
    char lcm_url[256];         /* "": LCM's default */
    char lidar_channel[64], features_channel[64], pose_channel[64], map_channel[64], status_channel[64];
    unsigned window_ms;        /* the runner's latency window */
    unsigned period_ms;        /* 0: a step (and a pose) per scan; else one every period_ms */
    unsigned scan_period_ms;   /* the sensor's scan period: the step budget when period_ms is 0 */
    unsigned map_every;        /* publish the map every N steps */
    char gpio_chip[64];        /* "": no GPIO */
    int gpio_step_line, gpio_trigger_line; /* -1: none */
} live_conf_t;
int conf_live(const char *path, live_conf_t *lc, char *err, size_t n);

#endif
