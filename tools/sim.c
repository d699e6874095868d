#include "sim.h"

#include "conf.h"
#include "geom.h"
#include "textparse.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *const sim_scenario_names[] = {"planar-paper", "planar-webmap", "planar-diffdrive", "planar-indoor", NULL};

/* Gaussian from the core's generator (deterministic per seed) */
static double gauss(lslam_rng_t *r)
{
    return (double)lslam_rng_normal(r);
}

/* The simulator's truth integrator: the car of paper eq. 1 in double, kept apart from the core's
 * float model (src/car.c) on purpose - the truth must not share a bug or a rounding with the
 * filter it judges. Everything else in the tools calls the core's model (geom_dr_step). */
static void car_step(const lslam_vehicle_t *car, double pose[3], double v, double s, double dt)
{
    const double L = car->L_m;
    const double T = tan(s);
    const double c = 1.0 / (1.0 - T * car->H_m / L);
    const double sp = sin(pose[2]);
    const double cp = cos(pose[2]);
    const double A = car->a_m * sp + car->b_m * cp;
    const double B = car->a_m * cp - car->b_m * sp;
    pose[0] += dt * v * c * (cp - T / L * A);
    pose[1] += dt * v * c * (sp + T / L * B);
    pose[2] = geom_wrap(pose[2] + dt * v * c * T / L);
}

/* The truth integrator of a robot reporting (v, omega): its centre of rotation moves on the exact
 * arc (not the core's first-order step), in double; independent of src/car.c as car_step is. */
static void robot_step(double pose[3], double v, double w, double dt)
{
    const double p0 = pose[2];
    const double p1 = p0 + w * dt;
    if (fabs(w * dt) < 1e-9) {
        pose[0] += v * dt * cos(p0 + 0.5 * w * dt);
        pose[1] += v * dt * sin(p0 + 0.5 * w * dt);
    } else {
        pose[0] += v / w * (sin(p1) - sin(p0));
        pose[1] -= v / w * (cos(p1) - cos(p0));
    }
    pose[2] = geom_wrap(p1);
}

/* the robot's sensor pose (the tracked point, a ahead and b left of the centre of rotation) */
static void robot_sensor(const lslam_vehicle_t *car, const double centre[3], double out[3])
{
    const double c = cos(centre[2]);
    const double s = sin(centre[2]);
    out[0] = centre[0] + car->a_m * c - car->b_m * s;
    out[1] = centre[1] + car->a_m * s + car->b_m * c;
    out[2] = centre[2];
}

typedef struct {
    const sim_config_t *c;
    double pose[3];
    double steer;
    size_t target;
    int wraps;
} follower_t;

/* the current waypoint, switched within at_waypoint_m; 1 when the last lap is over */
static int next_waypoint(follower_t *fw)
{
    const sim_config_t *c = fw->c;
    for (;;) {
        const double dx = c->wp[fw->target][0] - fw->pose[0];
        const double dy = c->wp[fw->target][1] - fw->pose[1];
        if (dx * dx + dy * dy >= c->at_waypoint_m * c->at_waypoint_m) {
            return 0;
        }
        if (fw->target + 1 == c->n_wp && ++fw->wraps >= c->laps) {
            return 1;
        }
        fw->target = (fw->target + 1) % c->n_wp;
    }
}

/* the robot's controller: toward the current waypoint, facing it (or facing away on a reverse
 * leg); a heading error beyond 5 deg is turned out on the spot (v = 0) at turn_rate_rps, a smaller
 * one steered out while driving. Returns 1 when the drive is over; (v, w) the true controls. */
static int robot_follow(follower_t *fw, double dt, double *v, double *w)
{
    const sim_config_t *c = fw->c;
    if (next_waypoint(fw) != 0) {
        return 1;
    }
    const int rev = c->wp_reverse != NULL && c->wp_reverse[fw->target];
    const double dx = c->wp[fw->target][0] - fw->pose[0];
    const double dy = c->wp[fw->target][1] - fw->pose[1];
    const double err = geom_wrap(atan2(dy, dx) + (rev ? M_PI : 0.0) - fw->pose[2]);
    const double turn_dt = c->turn_rate_rps * dt;
    if (fabs(err) > 5.0 * M_PI / 180.0) {
        *v = 0.0;
        *w = (fabs(err) < turn_dt ? fabs(err) / dt : c->turn_rate_rps) * (err > 0 ? 1.0 : -1.0);
        return 0;
    }
    *v = rev ? -c->speed_mps : c->speed_mps;
    *w = 2.0 * err;
    return 0;
}

/* steer toward the current waypoint (rate and angle limited, as in Bailey's simulators);
 * returns 1 when the drive is over */
static int follow(follower_t *fw, double dt)
{
    const sim_config_t *c = fw->c;
    if (next_waypoint(fw) != 0) {
        return 1;
    }
    const double dx = c->wp[fw->target][0] - fw->pose[0];
    const double dy = c->wp[fw->target][1] - fw->pose[1];
    double delta = geom_wrap(atan2(dy, dx) - fw->pose[2] - fw->steer);
    const double maxd = c->steer_rate_rps * dt;
    if (delta > maxd) delta = maxd;
    if (delta < -maxd) delta = -maxd;
    fw->steer += delta;
    if (fw->steer > c->max_steer_rad) fw->steer = c->max_steer_rad;
    if (fw->steer < -c->max_steer_rad) fw->steer = -c->max_steer_rad;
    return 0;
}

static int set_wp(sim_config_t *c, const double (*wp)[2], size_t n)
{
    c->wp = malloc(n * sizeof(*c->wp));
    if (c->wp == NULL) {
        return -1;
    }
    memcpy(c->wp, wp, n * sizeof(*wp));
    c->n_wp = n;
    return 0;
}

/* The project's own map for planar-paper: landmarks along both sides of the route, generated
 * deterministically (fixed seed) from one noise-free lap; see docs/simulator.md. */
static int make_roadside_map(sim_config_t *c, double spacing, double offset, double jitter,
                             double clear_road, double min_sep)
{
    /* one noise-free lap of the route, sampled every control step */
    size_t cap = 1u << 16;
    double (*path)[2] = malloc(cap * sizeof(*path));
    if (path == NULL) {
        return -1;
    }
    size_t np = 0;
    sim_config_t one = *c;
    one.laps = 1;
    follower_t fw = {&one, {c->start[0], c->start[1], c->start[2]}, 0.0, 0, 0};
    const double dt = (double)c->dt_us * 1e-6;
    while (np < cap && follow(&fw, dt) == 0) {
        path[np][0] = fw.pose[0];
        path[np][1] = fw.pose[1];
        np++;
        car_step(&c->vehicle, fw.pose, c->speed_mps, fw.steer, dt);
    }
    size_t lcap = 1024;
    c->lm = malloc(lcap * sizeof(*c->lm));
    if (c->lm == NULL) {
        free(path);
        return -1;
    }
    c->n_lm = 0;
    lslam_rng_t rng;
    lslam_rng_seed(&rng, 20140122u); /* fixed: the map is part of the scenario */
    double along = 0.0;
    for (size_t i = 1; i < np && c->n_lm + 2 < lcap; i++) {
        const double dx = path[i][0] - path[i - 1][0];
        const double dy = path[i][1] - path[i - 1][1];
        const double ds = sqrt(dx * dx + dy * dy);
        along += ds;
        if (along < spacing || ds <= 0.0) {
            continue;
        }
        along = 0.0;
        const double nx = -dy / ds;
        const double ny = dx / ds;
        for (int side = -1; side <= 1; side += 2) {
            const double jx = jitter * (2.0 * (double)lslam_rng_uniform(&rng) - 1.0);
            const double jy = jitter * (2.0 * (double)lslam_rng_uniform(&rng) - 1.0);
            const double x = path[i][0] + side * offset * nx + jx;
            const double y = path[i][1] + side * offset * ny + jy;
            int ok = 1;
            for (size_t j = 0; j < np && ok; j++) { /* not on the road */
                const double ex = path[j][0] - x;
                const double ey = path[j][1] - y;
                ok = ex * ex + ey * ey >= clear_road * clear_road;
            }
            for (size_t j = 0; j < c->n_lm && ok; j++) { /* unambiguous */
                const double ex = c->lm[j][0] - x;
                const double ey = c->lm[j][1] - y;
                ok = ex * ex + ey * ey >= min_sep * min_sep;
            }
            if (ok) {
                c->lm[c->n_lm][0] = x;
                c->lm[c->n_lm][1] = y;
                c->n_lm++;
            }
        }
    }
    free(path);
    return 0;
}

int sim_read_octave_map(const char *file, sim_config_t *c, char *err, size_t errlen)
{
    FILE *fp = fopen(file, "r");
    if (fp == NULL) {
        snprintf(err, errlen, "%s: %s", file, strerror(errno));
        return -1;
    }
    char line[512];
    long ln = 0;
    int rc = 0;
    double (*lm)[2] = NULL;
    double (*wp)[2] = NULL;
    size_t nlm = 0;
    size_t nwp = 0;
    while (rc == 0 && fgets(line, sizeof(line), fp) != NULL) {
        ln++;
        char name[16];
        unsigned rows;
        unsigned cols;
        int used = 0;
        if (line[0] == '#' || tp_end(line)) {
            continue;
        }
        if (sscanf(line, "%15s %u %u%n", name, &rows, &cols, &used) != 3 || !tp_end(line + used) || cols != 2 ||
            rows == 0 || rows > 100000) {
            snprintf(err, errlen, "%s:%ld: expected a block header 'lm N 2' or 'wp N 2'", file, ln);
            rc = -1;
            break;
        }
        double (*blk)[2] = malloc(rows * sizeof(*blk));
        if (blk == NULL) {
            rc = -1;
            break;
        }
        for (unsigned r = 0; r < rows; r++) {
            ln++;
            const char *q = line;
            if (fgets(line, sizeof(line), fp) == NULL || tp_f64s(&q, blk[r], 2) != 0 || !tp_end(q)) {
                snprintf(err, errlen, "%s:%ld: expected row %u of %u of block '%s' as 'x y'", file, ln,
                         r + 1, rows, name);
                rc = -1;
                break;
            }
        }
        if (rc == 0 && strcmp(name, "lm") == 0) {
            free(lm);
            lm = blk;
            nlm = rows;
        } else if (rc == 0 && strcmp(name, "wp") == 0) {
            free(wp);
            wp = blk;
            nwp = rows;
        } else {
            free(blk);
            if (rc == 0) {
                snprintf(err, errlen, "%s:%ld: unknown block '%s' (expected lm or wp)", file, ln - rows, name);
                rc = -1;
            }
        }
    }
    fclose(fp);
    if (rc == 0 && (lm == NULL || wp == NULL || nwp < 2)) {
        snprintf(err, errlen, "%s: needs an 'lm' block and a 'wp' block of at least 2 rows", file);
        rc = -1;
    }
    if (rc != 0) {
        free(lm);
        free(wp);
        return -1;
    }
    free(c->lm);
    free(c->wp);
    c->lm = lm;
    c->n_lm = nlm;
    c->wp = wp;
    c->n_wp = nwp;
    return 0;
}

void sim_config_free(sim_config_t *c)
{
    free(c->wp);
    free(c->lm);
    free(c->wp_reverse);
    c->wp = NULL;
    c->lm = NULL;
    c->wp_reverse = NULL;
}

/* planar-diffdrive's map: posts on a 4 m grid between the aisles, +-0.5 m jitter (fixed seed) */
static int make_post_map(sim_config_t *c)
{
    c->lm = malloc(64 * sizeof(*c->lm));
    if (c->lm == NULL) {
        return -1;
    }
    lslam_rng_t rng;
    lslam_rng_seed(&rng, 20140122u);
    c->n_lm = 0;
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < 6; j++) {
            const double jx = 0.5 * (2.0 * (double)lslam_rng_uniform(&rng) - 1.0);
            const double jy = 0.5 * (2.0 * (double)lslam_rng_uniform(&rng) - 1.0);
            c->lm[c->n_lm][0] = -2.0 + 4.0 * i + jx;
            c->lm[c->n_lm][1] = -2.0 + 4.0 * j + jy;
            c->n_lm++;
        }
    }
    return 0;
}

int sim_scenario(const char *name, const char *map_file, const char *root, sim_config_t *c, char *err,
                 size_t errlen)
{
    memset(c, 0, sizeof(*c));
    snprintf(c->name, sizeof(c->name), "%s", name);
    c->dt_us = 25000;  /* 40 Hz odometry, like the ACFR car */
    c->obs_every = 8;  /* 5 Hz laser */
    c->sigma_range = 0.1;
    c->sigma_bearing = 1.0 * M_PI / 180.0;
    c->max_range = 30.0;
    c->speed_mps = 3.0;
    c->steer_rate_rps = 20.0 * M_PI / 180.0;
    c->at_waypoint_m = 1.0;
    c->laps = 2;
    c->gate_chi2 = 11.8;
    c->new_chi2 = 11.8;
    /* nothing in the simulator hides a landmark from the sensor, so a confirmed landmark that
     * loses every sighting near it to another one is a duplicate (docs/algorithm.md 7) */
    c->retire_misses = 5;
    if (strcmp(name, "planar-paper") == 0) {
        /* the paper's Table 2 set-up: 30 m radius, 120 deg field of view; the ACFR car geometry
         * and its large speed noise (the regime of the real data); our own route and map */
        c->vehicle = lslam_car_acfr();
        c->max_steer_rad = 30.0 * M_PI / 180.0;
        c->sigma_v = 0.7;
        c->sigma_steer = 1.0 * M_PI / 180.0;
        c->fov = 120.0 * M_PI / 180.0;
        static const double route[][2] = {{42, 0},   {63, 7},    {73.5, 28}, {63, 49},  {38.5, 52.5},
                                          {28, 38.5}, {10.5, 42}, {-10.5, 52.5}, {-28, 42}, {-31.5, 17.5},
                                          {-17.5, 3.5}, {0, 0}};
        if (set_wp(c, route, sizeof(route) / sizeof(route[0])) != 0) {
            return -1;
        }
        c->start[0] = 0.0;
        c->start[1] = 0.0;
        c->start[2] = 0.0;
        if (map_file != NULL) {
            if (sim_read_octave_map(map_file, c, err, errlen) != 0) {
                return -1;
            }
        } else if (make_roadside_map(c, 6.0, 6.0, 1.0, 4.0, 4.0) != 0) {
            return -1;
        }
        return 0;
    }
    if (strcmp(name, "planar-webmap") == 0) {
        /* Bailey & Nieto's simulator settings (sim_maps/PROVENANCE.txt), 360 deg view */
        c->vehicle = lslam_car_bicycle(4.0f);
        c->max_steer_rad = 30.0 * M_PI / 180.0;
        c->sigma_v = 0.3;
        c->sigma_steer = 3.0 * M_PI / 180.0;
        c->fov = 2.0 * M_PI;
        c->start[0] = c->start[1] = c->start[2] = 0.0;
        const char *mf = map_file;
        char def[4096];
        if (mf == NULL) {
            snprintf(def, sizeof(def), "%s/sim_maps/bailey_example_webmap.txt", root ? root : conf_data_root());
            mf = def;
        }
        return sim_read_octave_map(mf, c, err, errlen);
    }
    if (strcmp(name, "planar-diffdrive") == 0) {
        /* a wheeled robot reporting (v, omega) in a 16 x 16 m hall of posts: it turns on the spot
         * at every corner and drives two of its six legs in reverse; a 270 deg laser of 8 m */
        c->vehicle = lslam_vehicle_rate(0.2f, 0.0f);
        c->speed_mps = 1.0;
        c->turn_rate_rps = 60.0 * M_PI / 180.0;
        c->sigma_v = 0.2;
        c->sigma_steer = 10.0 * M_PI / 180.0; /* the yaw rate's noise [rad/s] */
        c->sigma_range = 0.05;
        c->max_range = 8.0;
        c->fov = 270.0 * M_PI / 180.0;
        c->obs_every = 4; /* 10 Hz */
        c->at_waypoint_m = 0.2;
        static const double route[][2] = {{16, 0}, {16, 8}, {8, 8}, {8, 16}, {0, 16}, {0, 0}};
        static const unsigned char rev[] = {0, 0, 1, 0, 0, 1};
        if (set_wp(c, route, sizeof(route) / sizeof(route[0])) != 0) {
            return -1;
        }
        c->wp_reverse = malloc(sizeof(rev));
        if (c->wp_reverse == NULL) {
            return -1;
        }
        memcpy(c->wp_reverse, rev, sizeof(rev));
        c->start[0] = c->start[1] = c->start[2] = 0.0;
        if (map_file != NULL) {
            return sim_read_octave_map(map_file, c, err, errlen);
        }
        return make_post_map(c);
    }
    if (strcmp(name, "planar-indoor") == 0) {
        /* what real indoor drives do (speed and yaw-rate odometry, a short wide sensor, 18 posts
         * in a 10 x 8 m room, some 0.5-1 m apart) with the sensor's failings on: false and missed
         * detections, outliers, errors correlated in time, stops with a biased odometry */
        c->vehicle = lslam_vehicle_rate(0.1f, 0.0f);
        c->speed_mps = 0.4;
        c->turn_rate_rps = 45.0 * M_PI / 180.0;
        c->sigma_v = 0.05;
        c->sigma_steer = 4.0 * M_PI / 180.0; /* the yaw rate's noise [rad/s] */
        c->sigma_range = 0.08;
        c->sigma_bearing = 2.0 * M_PI / 180.0;
        c->max_range = 5.0;
        c->fov = 240.0 * M_PI / 180.0;
        c->obs_every = 8; /* 5 Hz */
        c->at_waypoint_m = 0.15;
        c->laps = 3;
        c->gate_chi2 = 9.21;
        c->new_chi2 = 9.21;
        c->clutter = 0.5;
        c->p_detect = 0.85;
        c->outlier_p = 0.03;
        c->outlier_k = 6.0;
        c->corr_s = 2.0;
        c->stop_s = 2.0;
        c->bias_v = 0.01;
        c->bias_u1 = 0.3 * M_PI / 180.0;
        static const double route[][2] = {{7, 1}, {8.5, 3.5}, {7, 6.5}, {3, 6.5}, {1.5, 4}, {3, 1}};
        if (set_wp(c, route, sizeof(route) / sizeof(route[0])) != 0) {
            return -1;
        }
        c->start[0] = 3.0;
        c->start[1] = 1.0;
        c->start[2] = 0.0;
        if (map_file != NULL) {
            return sim_read_octave_map(map_file, c, err, errlen);
        }
        static const double posts[][2] = {{0.5, 0.5}, {2.0, 0.3}, {2.6, 0.4},  {5.0, 0.2}, {6.2, 0.5}, {9.5, 0.5},
                                          {9.7, 2.5}, {9.4, 3.2}, {9.6, 6.0},  {7.8, 7.6}, {6.9, 7.7}, {4.5, 7.5},
                                          {1.8, 7.6}, {0.4, 6.5}, {0.3, 3.9},  {0.5, 3.1}, {5.0, 4.0}, {5.8, 4.3}};
        const size_t np = sizeof(posts) / sizeof(posts[0]);
        c->lm = malloc(np * sizeof(*c->lm));
        if (c->lm == NULL) {
            return -1;
        }
        memcpy(c->lm, posts, sizeof(posts));
        c->n_lm = np;
        return 0;
    }
    snprintf(err, errlen, "unknown scenario '%s' (known: planar-paper, planar-webmap, planar-diffdrive, planar-indoor; "
                          "6-DoF: 3d-noloop, 3d-loop32, 3d-loop64)", name);
    return -1;
}

typedef struct {
    double b;
    lslam_obs_t o;
} sorted_obs_t;

static int by_bearing(const void *a, const void *b)
{
    const double x = ((const sorted_obs_t *)a)->b;
    const double y = ((const sorted_obs_t *)b)->b;
    return (x > y) - (x < y);
}

int sim_run(const sim_config_t *c, uint64_t seed, drive_log_t *g)
{
    log_init(g);
    log_meta_t *m = &g->meta;
    snprintf(m->scenario, sizeof(m->scenario), "%s", c->name);
    m->seed = seed;
    m->vehicle = c->vehicle;
    m->sigma_v = c->sigma_v;
    m->sigma_steer = c->sigma_steer;
    m->sigma_range = c->sigma_range;
    m->sigma_bearing = c->sigma_bearing;
    m->max_range = c->max_range;
    m->fov = c->fov;
    m->start_x = c->start[0];
    m->start_y = c->start[1];
    m->start_phi = c->start[2];
    m->gate_chi2 = c->gate_chi2;
    m->new_chi2 = c->new_chi2;
    m->retire_misses = c->retire_misses;
    for (size_t i = 0; i < c->n_lm; i++) {
        if (log_add_landmark(g, c->lm[i][0], c->lm[i][1], (uint32_t)i) != 0) {
            return -1;
        }
    }
    lslam_rng_t rng;
    lslam_rng_seed(&rng, seed * 0x9E3779B97F4A7C15ull + 1u);
    const int robot = c->vehicle.motion == LSLAM_MOTION_RATE;
    follower_t fw = {c, {c->start[0], c->start[1], c->start[2]}, 0.0, 0, 0};
    double sensor[3] = {c->start[0], c->start[1], c->start[2]}; /* the tracked point's true pose */
    if (robot) {
        /* the start pose is the sensor's: the centre of rotation is behind it */
        const lslam_vehicle_t *car = &c->vehicle;
        fw.pose[0] -= car->a_m * cos(c->start[2]) - car->b_m * sin(c->start[2]);
        fw.pose[1] -= car->a_m * sin(c->start[2]) + car->b_m * cos(c->start[2]);
    }
    const double dt = (double)c->dt_us * 1e-6;
    /* the realism's own stream: the clean drive's draws are the same with it or without it */
    lslam_rng_t rr;
    lslam_rng_seed(&rr, seed * 0xD1B54A32D192ED03ull + 7u);
    const double p_det = c->p_detect > 0.0 ? c->p_detect : 1.0;
    const size_t cap_obs = c->n_lm + 1 + (c->clutter > 0.0 ? (size_t)(10.0 * c->clutter) + 16 : 0);
    sorted_obs_t *buf = malloc(cap_obs * sizeof(*buf));
    lslam_obs_t *obs = malloc(cap_obs * sizeof(*obs));
    /* per landmark: its correlated range and bearing errors and when they were last drawn */
    double(*cerr)[3] = calloc(c->n_lm + 1, sizeof(*cerr));
    /* per landmark: the scan after the one it was last missed at (0: never), for miss_persist */
    size_t *miss_at = calloc(c->n_lm + 1, sizeof(*miss_at));
    if (buf == NULL || obs == NULL || cerr == NULL || miss_at == NULL) {
        free(buf);
        free(obs);
        free(cerr);
        free(miss_at);
        return -1;
    }
    size_t scan_no = 0;
    for (size_t i = 0; i < c->n_lm; i++) cerr[i][2] = -1.0; /* not drawn yet */
    double stop_left = 0.0;
    size_t last_target = 0;
    int rc = 0;
    int64_t t = 0;
    const int64_t t_max = (int64_t)86400 * 1000000; /* a day: a route that never closes stops */
    for (long k = 0; t < t_max; k++) {
        double v = c->speed_mps;
        double u1 = 0.0;
        if (c->stop_s > 0.0 && fw.target != last_target) { /* a waypoint reached: stand still */
            stop_left = c->stop_s;
            last_target = fw.target;
        }
        const int standing = stop_left > 0.0;
        if (standing) {
            stop_left -= dt;
            v = 0.0;
            u1 = robot ? 0.0 : fw.steer;
        } else if (robot ? robot_follow(&fw, dt, &v, &u1) != 0 : follow(&fw, dt) != 0) {
            break;
        }
        if (!robot && !standing) {
            u1 = fw.steer;
        }
        double vn = v + c->sigma_v * gauss(&rng);
        double sn = u1 + c->sigma_steer * gauss(&rng);
        if (standing) { /* no wheel moves: the odometry reports its bias alone */
            vn = c->bias_v;
            sn = robot ? c->bias_u1 : u1 + c->bias_u1;
        }
        if (log_add_control(g, t, (float)vn, (float)sn) != 0) {
            rc = -1;
            break;
        }
        log_set_truth(g, g->n_ev - 1, sensor[0], sensor[1], sensor[2]);
        if (robot) {
            robot_step(fw.pose, v, u1, dt);
            robot_sensor(&c->vehicle, fw.pose, sensor);
        } else {
            car_step(&c->vehicle, fw.pose, v, u1, dt);
            memcpy(sensor, fw.pose, sizeof(sensor));
        }
        t += c->dt_us;
        if ((k + 1) % c->obs_every == 0) {
            size_t n = 0;
            for (size_t i = 0; i < c->n_lm; i++) {
                const double dx = c->lm[i][0] - sensor[0];
                const double dy = c->lm[i][1] - sensor[1];
                const double r = sqrt(dx * dx + dy * dy);
                const double b = geom_wrap(atan2(dy, dx) - sensor[2]);
                if (r > c->max_range || fabs(b) > 0.5 * c->fov) {
                    continue;
                }
                /* the clean errors are drawn whatever the realism does with them: the drive's stream
                 * (and so its odometry) stays the clean drive's */
                double er = c->sigma_range * gauss(&rng);
                double eb = c->sigma_bearing * gauss(&rng);
                /* a landmark missed at the previous scan: missed again with miss_persist */
                const int again = c->miss_persist > 0.0 && miss_at[i] != 0u && miss_at[i] == scan_no;
                const double p_i = again ? 1.0 - c->miss_persist : p_det;
                if (p_i < 1.0 && (double)lslam_rng_uniform(&rr) > p_i) {
                    miss_at[i] = scan_no + 1u;
                    continue; /* missed */
                }
                if (c->corr_s > 0.0) {
                    /* AR(1) per landmark, stationary std sigma: rho = exp(-dt / T) over the time
                     * since the landmark's last sighting */
                    const double tn = (double)t * 1e-6;
                    const double rho = cerr[i][2] < 0.0 ? 0.0 : exp(-(tn - cerr[i][2]) / c->corr_s);
                    const double w = sqrt(1.0 - rho * rho);
                    cerr[i][0] = rho * cerr[i][0] + w * c->sigma_range * gauss(&rr);
                    cerr[i][1] = rho * cerr[i][1] + w * c->sigma_bearing * gauss(&rr);
                    cerr[i][2] = tn;
                    er = cerr[i][0];
                    eb = cerr[i][1];
                }
                if (c->outlier_p > 0.0 && (double)lslam_rng_uniform(&rr) < c->outlier_p) {
                    er = c->outlier_k * c->sigma_range * gauss(&rr);
                    eb = c->outlier_k * c->sigma_bearing * gauss(&rr);
                    /* a sensor reports nothing outside its own range and field of view */
                    if (r + er > c->max_range || r + er < 0.05 || fabs(geom_wrap(b + eb)) > 0.5 * c->fov) {
                        continue;
                    }
                }
                double rn = r + er;
                const double bn = geom_wrap(b + eb);
                if (rn < 0.05) {
                    rn = 0.05;
                }
                buf[n].b = bn;
                buf[n].o.range_m = (float)rn;
                buf[n].o.bearing_rad = (float)bn;
                buf[n].o.id = (uint32_t)i;
                n++;
            }
            /* false detections: a Poisson count, uniform in range and in the field of view; no
             * landmark's id (the truth knows them as clutter) */
            if (c->clutter > 0.0) {
                const double lim = exp(-c->clutter);
                double prod = (double)lslam_rng_uniform(&rr);
                for (size_t q = 0; prod > lim && n + 1 < cap_obs; q++) {
                    const double rcl = 0.3 + (c->max_range - 0.3) * (double)lslam_rng_uniform(&rr);
                    const double fov = c->fov < 2.0 * M_PI ? c->fov : 2.0 * M_PI;
                    const double bc = geom_wrap(fov * ((double)lslam_rng_uniform(&rr) - 0.5));
                    buf[n].b = bc;
                    buf[n].o.range_m = (float)rcl;
                    buf[n].o.bearing_rad = (float)bc;
                    buf[n].o.id = LSLAM_ID_UNKNOWN;
                    n++;
                    prod *= (double)lslam_rng_uniform(&rr);
                }
            }
            qsort(buf, n, sizeof(*buf), by_bearing);
            if (n > LSLAM_MAX_OBS) {
                n = LSLAM_MAX_OBS; /* a scan is capped at the core's capacity */
            }
            for (size_t i = 0; i < n; i++) {
                obs[i] = buf[i].o;
            }
            if (log_add_scan(g, t, obs, (uint16_t)n) != 0) {
                rc = -1;
                break;
            }
            log_set_truth(g, g->n_ev - 1, sensor[0], sensor[1], sensor[2]);
            scan_no++;
        }
    }
    free(buf);
    free(obs);
    free(cerr);
    free(miss_at);
    return rc;
}
