/* The 6-DoF log format (docs/log-format.md, "6-DoF logs"): a directory with log.txt (the
 * controls and scans a vehicle recorded, one control per step and the step's scan), and
 * optionally truth.txt and landmarks.txt; read into and written from a drive3_t. Host side. */
#ifndef LSLAM_TOOLS_LOG3_H
#define LSLAM_TOOLS_LOG3_H

#include <stddef.h>
#include <stdint.h>

#include "drive3.h"

typedef struct {
    char scenario[64];
    uint64_t seed;
    float sigma_v[3], sigma_w[3];            /* control noise: velocity (airplane: [0]) and rates */
    float sigma_range, sigma_az, sigma_el;   /* spherical measurement noise */
    float max_range;                         /* the sensor's range [m] */
    float view_az, view_el;                  /* its full view in azimuth and elevation [rad] ('# view';
                                                0: not known) */
    float view_yaw, view_pitch;              /* the view's centre direction in the body frame [rad]
                                                ('# view AZ EL YAW PITCH'; 0 0: body X) */
    char impairments[128];                   /* a simulation's impairments, as the '# impairments'
                                                comment says them ("": none) */
} log3_meta_t;

/* 1 when PATH (a directory or its log.txt) starts with the 6-DoF log's first line */
int log3_is(const char *path);

/* write DIR/log.txt (and truth.txt, landmarks.txt when d has truth); 0, or -1 printing why */
int log3_write_dir(const drive3_t *d, const log3_meta_t *m, const char *dir);

/* read DIR or DIR/log.txt; the truth files are optional (without them d->has_truth = 0).
 * Every malformed line is refused with FILE:LINE and nothing is returned. 0, or -1 with err */
int log3_read_dir(drive3_t *d, log3_meta_t *m, const char *path, char *err, size_t errlen);

/* the 6-DoF filter's parameters for a log: the defaults with its vehicle, noise and sensor (its
 * view, for the negative evidence, where the log gives one) */
void log3_params(const drive3_t *d, const log3_meta_t *m, lslam3_params_t *prm);

#endif
