/* Planar simulator (host side): a car follows waypoints with rate-limited steering, or a robot
 * reporting (v, omega) turns on the spot toward each waypoint and drives (some legs in reverse);
 * the filter gets the controls plus white noise; a range-bearing laser with radius, field of view
 * and noise. Scenarios are documented in docs/simulator.md. */
#ifndef LSLAM_TOOLS_SIM_H
#define LSLAM_TOOLS_SIM_H

#include <stddef.h>
#include <stdint.h>

#include "log.h"

typedef struct {
    char name[64];
    lslam_vehicle_t vehicle;
    double speed_mps, max_steer_rad, steer_rate_rps;
    int64_t dt_us;  /* control period */
    int obs_every;  /* a scan every obs_every control periods */
    double sigma_v, sigma_steer, sigma_range, sigma_bearing; /* sigma_steer: the yaw rate's for a robot */
    double turn_rate_rps;  /* robot: yaw rate of a turn on the spot */
    unsigned char *wp_reverse; /* robot: 1 = the leg to waypoint i is driven in reverse (or NULL) */
    double max_range, fov;
    double at_waypoint_m;
    int laps;
    double start[3];
    double (*wp)[2];
    size_t n_wp;
    double (*lm)[2];
    size_t n_lm;
    double gate_chi2, new_chi2; /* recommended association thresholds */
    unsigned retire_misses;     /* recommended retirement (the simulated sensor's misses are
                                   independent: nothing occludes a landmark) */
    /* what real sensors do (docs/simulator.md "Realism"; all off by default: the drives and their
     * random streams are then the clean ones; every one draws from a stream of its own) */
    double clutter;         /* false detections per scan (Poisson mean), uniform in the field of view */
    double p_detect;        /* the probability a landmark in view is detected (1: always; 0 read as 1) */
    double miss_persist;    /* with p_detect: the probability a landmark missed at the previous scan is
                               missed again (0: each miss independent, p_detect's alone) */
    double outlier_p, outlier_k; /* with probability outlier_p an observation's error is outlier_k x sigma */
    double corr_s;          /* the observation errors' correlation time [s] (AR(1) per landmark; 0: white) */
    double stop_s;          /* the vehicle stands still this long at every waypoint [s] */
    double bias_v, bias_u1; /* what the odometry reports while it stands still (speed, yaw rate or steering) */
} sim_config_t;

/* names of the built-in scenarios, NULL-terminated */
extern const char *const sim_scenario_names[];

/* build scenario `name`; map_file replaces the built-in map (Octave text "lm"/"wp" format);
 * 0 on success, else err says why */
int sim_scenario(const char *name, const char *map_file, const char *root, sim_config_t *c, char *err,
                 size_t errlen);
void sim_config_free(sim_config_t *c);
/* read an Octave text map ("lm N 2" rows, "wp N 2" rows) */
int sim_read_octave_map(const char *file, sim_config_t *c, char *err, size_t errlen);
/* simulate one drive with noise seed `seed` into log g (initialised here) */
int sim_run(const sim_config_t *c, uint64_t seed, drive_log_t *g);

#endif
