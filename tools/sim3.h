/* The 3-D simulator (the paper's section 5.2 set-up): an airplane-like vehicle (eq. 3: speed
 * along body X, roll and pitch rates) with a pan-tilt 3-D laser of 4 m radius and 120 deg field
 * of view both ways, the paper's noise, on three scenarios: 3d-noloop (20 m of varied
 * manoeuvres, no revisit), 3d-loop32 (one loop on a tilted 3-D curve, 32 m) and 3d-loop64 (64 m).
 * The map of a scenario is fixed; the seed draws the control and measurement noise. The truth is
 * integrated in double with its own rotation code, apart from the core's float model.
 * docs/simulator.md. Host side: allocates. */
#ifndef LSLAM_TOOLS_SIM3_H
#define LSLAM_TOOLS_SIM3_H

#include <stddef.h>
#include <stdint.h>

#include "drive3.h"

extern const char *const sim3_scenario_names[]; /* NULL-terminated */

/* 1 when name is a 3-D scenario */
int sim3_is(const char *name);

typedef struct {
    double dt_s, speed_mps;
    double sigma_v_mps, sigma_w_rps;                    /* control noise (speed; roll and pitch rates) */
    double sigma_range_m, sigma_az_rad, sigma_el_rad;   /* measurement noise */
    double range_m, half_fov_rad;                       /* the laser: 4 m, +-60 deg both ways */
    size_t steps, landmarks;                            /* the drive's steps and the map's landmarks */
} sim3_config_t;

typedef struct {
    double path_m;          /* length of the true path */
    double climb_m;         /* its height range */
    size_t observed;        /* landmarks observed at least once */
    double in_view_mean;    /* observations per scan */
    size_t in_view_max;
    size_t dropped;         /* in view beyond LSLAM3_MAX_OBS (the nearest kept) */
    size_t missed;          /* in view, not detected (p_detect) */
    size_t clutter;         /* false detections written */
    size_t clutter_dropped; /* false detections beyond LSLAM3_MAX_OBS */
    size_t outliers;        /* observations with outlier errors */
} sim3_info_t;

/* what a real 3-D sensor does beside its Gaussian noise (all 0: a clean drive) */
typedef struct {
    double clutter;              /* false detections per scan, Poisson mean, uniform in range (0.3 m to the
                                    laser's) and in both angles of the view; no landmark's id */
    double p_detect;             /* probability that a landmark in view is detected (0 or 1: always) */
    double outlier_p, outlier_k; /* with probability outlier_p an observation's errors are outlier_k x
                                    their sigmas */
    double miss_persist;         /* with p_detect: the probability a landmark missed at the previous scan
                                    is missed again (0: independent misses) */
} sim3_impair_t;

/* the drive of scenario `name` with noise seed `seed` (spherical observations, ids = landmark
 * index + 1, loop_step where the loop closes); 0, or -1 with err */
int sim3_make(const char *name, uint64_t seed, drive3_t *d, sim3_config_t *cfg, sim3_info_t *info, char *err,
              size_t errlen);
/* the same with the impairments imp (NULL or all 0: the clean drive, the same to the bit): drawn
 * from a stream of their own, so an impaired drive has the clean one's controls and the same
 * errors on the observations it keeps; a scan holds at most LSLAM3_MAX_OBS (false detections
 * beyond it dropped, counted in info->clutter_dropped) */
int sim3_make_impaired(const char *name, uint64_t seed, const sim3_impair_t *imp, drive3_t *d, sim3_config_t *cfg,
                       sim3_info_t *info, char *err, size_t errlen);

/* the 6-DoF filter's parameters for a scenario: the defaults with its noise and laser */
void sim3_params(const sim3_config_t *cfg, lslam3_params_t *prm);

#endif
