/* lslam live: the onboard process. Reads the CAN bus (SocketCAN) and the laser (LCM), runs the
 * filter through the pipeline and runner that replay uses, publishes pose, map and status on LCM,
 * (with dof = 6 in its configuration: the 6-DoF filter, fed controls3_t and features3d_t /
 * points3d_t over LCM through the 6-DoF pipeline and runner),
 * pulses a GPIO line per step, reports its step time against the budget, the latency from a scan's
 * arrival to its pose, overruns and counters, and stops cleanly on SIGINT / SIGTERM.
 * Nothing is allocated per message once running: the messages are decoded into fixed buffers
 * and encoded from fixed arrays. */
#include <errno.h>
#include <inttypes.h>
#include <lcm/lcm.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "common.h"
#include "conf.h"
#include "live.h"

#include "can/gen/vehicle_can.h"
#include "lcm/lcm_msgs.h"
#include "linux/gpio.h"
#include "linux/socketcan.h"
#include "lslam_msg_drive_t.h"
#include "lslam_msg_map_t.h"
#include "lslam_msg_pose_t.h"
#include "lslam_msg_status_t.h"
#include "lslam/checkpoint.h"
#include "lslam/mapio.h"
#include "lslam_msg_controls3_t.h"
#include "mapfile.h"
#include "params3.h"
#include "pipeline.h"

#define NOPT(a) (sizeof(a) / sizeof((a)[0]))

static volatile sig_atomic_t g_stop;

/* the configuration localises (no new landmarks) */
static int live_localises(const live_conf_t *lc)
{
    return lc->dof == 6 ? lc->prm3.localise != 0u : lc->localise != 0u;
}

static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
}

static int64_t wall_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static double mono_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* the last scans' arrival times, for the latency from arrival to publication */
#define ARRIVALS 64
typedef struct {
    int64_t t[ARRIVALS];       /* the scan's time on the arrival clock */
    double mono[ARRIVALS];     /* when it arrived (monotonic) */
    unsigned head;
} arrivals_t;

typedef struct {
    live_conf_t *lc;
    lcm_t *lcm;
    lslam_filter_t *f;
    lslam_runner_t *rn;
    lslam_pipeline_t *pl;
    lslam_gpio_t gpio;
    arrivals_t arr;
    size_t lcm_bad, lcm_msgs;
    /* figures */
    double *step_ms, *latency_ms;
    size_t n_steps, n_lat, cap;
    size_t overruns, poses, maps, checkpoints;
    unsigned ckpt_mark;      /* checkpoint_every: the last multiple written */
    double budget_ms;
    /* a sensor silent for longer than sensor_timeout_ms: said once per silence, counted */
    double last_can_s, last_laser_s;
    int can_silent, laser_silent;
    size_t can_silences, laser_silences;
    int no_odometry_said;    /* scans arrived and never an odometry sample: said once */
    void *drive_msg;         /* the drive's settings (drive_t), encoded once, published with every map */
    int drive_len;
    /* dof = 6: the 6-DoF face */
    lslam3_filter_t *f3;
    lslam3_runner_t *rn3;
    lslam3_pipeline_t *pl3;
} live_t;

/* a silence of one sensor: say when it starts (once) and when it ends */
static void watch(const char *what, double last_s, double now, double limit_s, int *silent, size_t *count)
{
    if (!*silent && now - last_s > limit_s) {
        *silent = 1;
        (*count)++;
        fprintf(stderr, "lslam live: no %s for %.1f s\n", what, now - last_s);
    } else if (*silent && now - last_s <= limit_s) {
        *silent = 0;
        fprintf(stderr, "lslam live: %s again\n", what);
    }
}

static lslam_lidar_msg_t g_lidar;
static lslam_features_msg_t g_features;
static lslam_controls3_msg_t g_controls3;
static lslam_features3d_msg_t g_features3d;
static lslam_points3d_msg_t g_points3d;

static void note_arrival(live_t *L, int64_t t)
{
    L->arr.t[L->arr.head % ARRIVALS] = t;
    L->arr.mono[L->arr.head % ARRIVALS] = mono_s();
    L->arr.head++;
}

/* the drive's settings for lcm-logger to record beside the sensors (lslam replay reads them):
 * the configuration's lines with the filter's choices appended; encoded once at the start (nothing
 * is allocated per message while running) */
static int make_drive(live_t *L, const lslam_params_t *prm, const char *source)
{
    const live_conf_t *lc = L->lc;
    char *text = NULL;
    size_t len = 0;
    int rc = 0;
    if (lc->dof == 6) { /* what convert writes for a 6-DoF drive: replay reads it back (tools/params3.h) */
        static char t3[8192];
        params3_text(&lc->prm3, lc->start_p, lc->start_R, t3, sizeof(t3));
        text = strdup(t3);
        if (text == NULL) return -1;
    } else {
        FILE *fp = open_memstream(&text, &len);
        if (fp == NULL) return -1;
        const int w = conf_write_drive(fp, &lc->meta, prm, lc->start);
        fprintf(fp, "filter = %s\nparticles = %u\nseed = %" PRIu64 "\nmax_updates = %u\njoint_compat = %u\nwindow_ms = %u\n",
                lc->filter, lc->particles, lc->seed, lc->max_updates, lc->joint_compat, lc->window_ms);
        fprintf(fp, "lidar_channel = %s\nfeatures_channel = %s\n", lc->lidar_channel, lc->features_channel);
        rc = fclose(fp) != 0 || w != 0 ? -1 : 0;
    }
    lslam_msg_drive_t m = {wall_us(), (char *)source, text};
    L->drive_len = lslam_msg_drive_t_encoded_size(&m);
    L->drive_msg = rc == 0 ? malloc((size_t)L->drive_len) : NULL;
    if (L->drive_msg == NULL || lslam_msg_drive_t_encode(L->drive_msg, 0, L->drive_len, &m) != L->drive_len) rc = -1;
    free(text);
    return rc;
}

/* published at the start and with every map, so that a logger started later records them too */
static int publish_drive(live_t *L)
{
    return lcm_publish(L->lcm, L->lc->drive_channel, L->drive_msg, (unsigned)L->drive_len);
}

static void on_lcm(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    live_t *L = user;
    const int64_t now = wall_us();
    L->lcm_msgs++;
    L->last_laser_s = mono_s();
    if (strcmp(channel, L->lc->lidar_channel) == 0) {
        if (lslam_lcm_decode_lidar(rbuf->data, rbuf->data_size, &g_lidar) != LSLAM_LCM_OK) {
            L->lcm_bad++;
            return;
        }
        (void)lslam_pipeline_lidar(L->pl, &g_lidar, now);
        note_arrival(L, lslam_pipeline_scan_time(L->pl, g_lidar.utime));
    } else {
        if (lslam_lcm_decode_features(rbuf->data, rbuf->data_size, &g_features) != LSLAM_LCM_OK) {
            L->lcm_bad++;
            return;
        }
        (void)lslam_pipeline_features(L->pl, &g_features, now);
        note_arrival(L, lslam_pipeline_scan_time(L->pl, g_features.utime));
    }
}

/* dof = 6: a control or a scan on the vehicle's one clock; the runner's clock follows it (the
 * pipeline keeps the clocks' offset) */
static void on_lcm3(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    live_t *L = user;
    const int64_t now = wall_us();
    L->lcm_msgs++;
    const live_conf_t *lc = L->lc;
    int64_t t;
    lslam_lcm_result_t r;
    if (strcmp(channel, lc->controls3_channel) == 0) {
        r = lslam_lcm_decode_controls3(rbuf->data, rbuf->data_size, &g_controls3);
        t = g_controls3.utime;
        if (r == LSLAM_LCM_OK) {
            L->last_can_s = mono_s(); /* the controls: the odometry's silence watch */
            (void)lslam3_pipeline_controls(L->pl3, &g_controls3);
        }
    } else if (strcmp(channel, lc->features3d_channel) == 0) {
        r = lslam_lcm_decode_features3d(rbuf->data, rbuf->data_size, &g_features3d);
        t = g_features3d.utime;
        if (r == LSLAM_LCM_OK) (void)lslam3_pipeline_features3d(L->pl3, &g_features3d);
    } else {
        r = lslam_lcm_decode_points3d(rbuf->data, rbuf->data_size, &g_points3d);
        t = g_points3d.utime;
        if (r == LSLAM_LCM_OK) (void)lslam3_pipeline_points3d(L->pl3, &g_points3d);
    }
    if (r != LSLAM_LCM_OK) {
        L->lcm_bad++;
        return;
    }
    lslam3_pipeline_arrival(L->pl3, t, now);
    if (strcmp(channel, lc->controls3_channel) != 0) {
        L->last_laser_s = mono_s();
        note_arrival(L, t);
    }
}

/* the runner's face of the drive's dimension */
static int runner_next(live_t *L, int drain, lslam_runner_event_t *ev)
{
    if (L->lc->dof == 6) return drain ? lslam3_runner_drain(L->rn3, ev) : lslam3_runner_next(L->rn3, ev);
    return drain ? lslam_runner_drain(L->rn, ev) : lslam_runner_next(L->rn, ev);
}

/* the runner's next due time on the arrival clock (INT64_MAX: none) */
static int64_t runner_next_due(const live_t *L)
{
    if (L->lc->dof != 6) return lslam_runner_next_due(L->rn);
    return lslam3_pipeline_next_due(L->pl3);
}

static void runner_set_time(live_t *L, int64_t arrival_us)
{
    if (L->lc->dof != 6) {
        lslam_runner_set_time(L->rn, arrival_us);
    } else {
        lslam3_pipeline_set_time(L->pl3, arrival_us);
    }
}

/* controls (odometry) fed, scans through the pipeline */
static unsigned odometry_fed(const live_t *L)
{
    return L->lc->dof == 6 ? lslam3_runner_counters(L->rn3)->odometry_fed : lslam_runner_counters(L->rn)->odometry_fed;
}

static unsigned scans_in(const live_t *L)
{
    return L->lc->dof == 6 ? L->pl3->cnt.feature_scans + L->pl3->cnt.point_scans
                           : L->pl->cnt.lidar_scans + L->pl->cnt.feature_scans;
}

static uint8_t g_out[1 << 20];

static void publish_pose(live_t *L, int64_t t_us)
{
    lslam_msg_pose_t m;
    memset(&m, 0, sizeof(m));
    m.utime = t_us;
    if (L->lc->dof == 6) {
        float p[3], R[9];
        if (lslam3_estimate(L->f3, p, R) != LSLAM_OK) return;
        for (int i = 0; i < 3; i++) m.pos[i] = (double)p[i];
        lslam_lcm_quat_of(R, m.orientation);
    } else {
        lslam_pose_t est;
        if (lslam_estimate(L->f, &est, NULL) != LSLAM_OK) return;
        m.pos[0] = est.x_m;
        m.pos[1] = est.y_m;
        m.orientation[0] = cos(0.5 * (double)est.phi_rad);
        m.orientation[3] = sin(0.5 * (double)est.phi_rad);
    }
    const int len = lslam_msg_pose_t_encode(g_out, 0, (int)sizeof(g_out), &m);
    if (len > 0 && lcm_publish(L->lcm, L->lc->pose_channel, g_out, (unsigned)len) == 0) L->poses++;
}

#define MAP_ROWS MAP_MSG_ROWS
static uint8_t g_pub_map[LSLAM_MAP_HEADER_BYTES + LSLAM_MAP_RECORD2_BYTES * LSLAM_MAX_LANDMARKS +
                         LSLAM_MAP_RECORD3_BYTES * LSLAM3_MAX_LANDMARKS];
static map_rows_t g_rows;

/* the best particle's map, in the map format (what a file holds) and so as map_t */
static void publish_map(live_t *L, int64_t t_us)
{
    size_t len = 0;
    const lslam_status_t st = L->lc->dof == 6
                                  ? lslam3_map_write(L->f3, lslam3_best_particle(L->f3), g_pub_map, sizeof(g_pub_map), &len)
                                  : lslam_map_write(L->f, lslam_best_particle(L->f), g_pub_map, sizeof(g_pub_map), &len);
    if (st != LSLAM_OK) return;
    map_rows_of(g_pub_map, len, &g_rows);
    const int n = map_rows_encode(&g_rows, t_us, g_out, (int)sizeof(g_out));
    if (n > 0 && lcm_publish(L->lcm, L->lc->map_channel, g_out, (unsigned)n) == 0) L->maps++;
}

/* the 6-DoF counters by name (the planar names where the counter is the same) */
static int status3_counters(const live_t *L, char **names, int64_t *vals)
{
    static const char *k_names[] = {"controls", "scans", "resamples", "matched", "updates", "new_landmarks",
                                    "ignored", "conflicts", "pool_full", "dense_full", "frozen", "reentered",
                                    "rejected_inputs", "numeric_faults", "psd_repairs", "weight_resets", "time_gaps",
                                    "runner_late", "runner_duplicates", "runner_full", "runner_forced",
                                    "runner_refused", "lcm_malformed", "bad_controls", "obs_dropped", "capped"};
    const lslam3_counters_t *c = lslam3_counters(L->f3);
    const lslam_runner_counters_t *r = lslam3_runner_counters(L->rn3);
    const int64_t v[] = {c->controls, c->scans, c->resamples, c->matched, c->updates, c->new_landmarks, c->ignored,
                         c->conflicts, c->pool_full, c->dense_full, c->frozen, c->reentered, c->rejected_inputs,
                         c->numeric_faults, c->psd_repairs, c->weight_resets, c->time_gaps, r->late, r->duplicates,
                         r->full, r->forced, r->refused, (int64_t)L->lcm_bad, L->pl3->cnt.bad_controls,
                         L->pl3->cnt.obs_dropped, c->capped};
    const int nc = (int)(sizeof(v) / sizeof(v[0]));
    for (int i = 0; i < nc; i++) {
        names[i] = (char *)k_names[i];
        vals[i] = v[i];
    }
    return nc;
}

static int status_counters(const live_t *L, char **names, int64_t *vals)
{
    static const char *k_names[] = {"controls", "scans", "resamples", "matched", "new_landmarks", "ignored",
                                    "out_of_range", "conflicts", "pool_full", "dense_full", "frozen", "reentered",
                                    "deleted", "evicted", "promoted", "rejected_inputs", "numeric_faults",
                                    "psd_repairs", "weight_resets", "runner_late", "runner_duplicates",
                                    "runner_full", "runner_forced", "runner_refused", "can_frames",
                                    "can_refused", "lcm_malformed", "obs_dropped", "capped"};
    const lslam_counters_t *c = lslam_counters(L->f);
    const lslam_runner_counters_t *r = lslam_runner_counters(L->rn);
    const int64_t v[] = {c->controls, c->scans, c->resamples, c->matched, c->new_landmarks, c->ignored,
                         c->out_of_range, c->conflicts, c->pool_full, c->dense_full, c->frozen, c->reentered,
                         c->deleted, c->evicted, c->promoted, c->rejected_inputs, c->numeric_faults, c->psd_repairs,
                         c->weight_resets, r->late, r->duplicates, r->full, r->forced, r->refused,
                         L->pl->can.cnt.frames, L->pl->cnt.can_refused, (int64_t)L->lcm_bad, L->pl->cnt.obs_dropped, c->capped};
    const int nc = (int)(sizeof(v) / sizeof(v[0]));
    for (int i = 0; i < nc; i++) {
        names[i] = (char *)k_names[i];
        vals[i] = v[i];
    }
    return nc;
}

static void publish_status(live_t *L, int64_t t_us, float ess, float step_ms)
{
    static char *names[40];
    static int64_t vals[40];
    const int nc = L->lc->dof == 6 ? status3_counters(L, names, vals) : status_counters(L, names, vals);
    lslam_msg_status_t m;
    memset(&m, 0, sizeof(m));
    m.utime = t_us;
    m.filter = (char *)L->lc->filter;
    m.particles = (int32_t)L->lc->particles;
    m.ess = ess;
    m.landmarks = L->lc->dof == 6 ? lslam3_landmark_count(L->f3, lslam3_best_particle(L->f3))
                                  : run_map_count(L->f, lslam_best_particle(L->f));
    m.step_ms = step_ms;
    m.period_ms = (float)L->budget_ms;
    m.overruns = (int64_t)L->overruns;
    m.ncounters = nc;
    m.counter_names = names;
    m.counters = vals;
    const int len = lslam_msg_status_t_encode(g_out, 0, (int)sizeof(g_out), &m);
    if (len > 0) (void)lcm_publish(L->lcm, L->lc->status_channel, g_out, (unsigned)len);
}

/* one step: every due sample (all of them when drain), the GPIO line high meanwhile, the outputs
 * after each scan (or once, at the step's end, with a fixed period) */
static int save_checkpoint(live_t *L);

static void step(live_t *L, int drain)
{
    const double t0 = mono_s();
    (void)lslam_gpio_step(&L->gpio, 1);
    lslam_runner_event_t ev;
    int64_t last_scan = INT64_MIN;
    float ess = 0.0f;
    int fed = 0;
    for (;;) {
        const int got = runner_next(L, drain, &ev);
        if (!got) break;
        fed++;
        if (ev.kind != LSLAM_SAMPLE_SCAN || ev.status != LSLAM_OK) continue;
        last_scan = ev.t_us;
        ess = ev.rep.ess;
        if (L->lc->period_ms == 0) {
            publish_pose(L, ev.t_us);
            /* latency: from the scan's arrival to its pose */
            for (unsigned i = 0; i < ARRIVALS && i < L->arr.head; i++) {
                const unsigned k = (L->arr.head - 1u - i) % ARRIVALS;
                if (L->arr.t[k] == ev.t_us) {
                    if (L->n_lat < L->cap) L->latency_ms[L->n_lat++] = (mono_s() - L->arr.mono[k]) * 1e3;
                    break;
                }
            }
        }
    }
    if (L->lc->period_ms != 0 && last_scan != INT64_MIN) publish_pose(L, last_scan);
    (void)lslam_gpio_step(&L->gpio, 0);
    if (fed == 0) return;
    const double ms = (mono_s() - t0) * 1e3;
    if (L->n_steps < L->cap) L->step_ms[L->n_steps++] = ms;
    if (ms > L->budget_ms) L->overruns++;
    if (last_scan != INT64_MIN) {
        if (L->n_steps % L->lc->map_every == 0) {
            publish_map(L, last_scan);
            (void)publish_drive(L);
        }
        publish_status(L, last_scan, ess, (float)ms);
        const unsigned scans = L->lc->dof == 6 ? lslam3_counters(L->f3)->scans : lslam_counters(L->f)->scans;
        if (L->lc->checkpoint_every != 0u && scans / L->lc->checkpoint_every != L->ckpt_mark) {
            L->ckpt_mark = scans / L->lc->checkpoint_every;
            (void)save_checkpoint(L); /* said when it fails; the run goes on */
        }
    }
}

/* the planar filter, its runner and pipeline from the file's settings; 0, or -1 said on stderr */
static int setup2(live_t *L, const char *def, lslam_params_t *prm)
{
    const live_conf_t *lc = L->lc;
    lslam_filter_kind_t kind;
    if (lslam_filter_parse(lc->filter, &kind) != LSLAM_OK) {
        fprintf(stderr, "lslam live: %s: filter = %s: not a filter (lslam, lslam-exact, lslam-paper, fastslam1, "
                        "fastslam2)\n", def, lc->filter);
        return -1;
    }
    drive_log_t g;
    memset(&g, 0, sizeof(g));
    g.meta = lc->meta;
    run_params_for_log(&g, kind, (uint16_t)(lc->particles > 65535 ? 65535 : lc->particles), prm);
    if (lc->particles > LSLAM_MAX_PARTICLES) prm->n_particles = 0; /* refused below, with its range */
    prm->max_updates = (uint16_t)lc->max_updates;
    prm->joint_compat = (uint8_t)lc->joint_compat;
    prm->localise = (uint8_t)lc->localise;
    L->f = filter_alloc();
    L->rn = calloc(1, sizeof(*L->rn));
    L->pl = calloc(1, sizeof(*L->pl));
    if (L->f == NULL || L->rn == NULL || L->pl == NULL) {
        fprintf(stderr, "lslam live: out of memory\n");
        return -1;
    }
    const lslam_pose_t start = {(float)lc->start[0], (float)lc->start[1], (float)lc->start[2]};
    const lslam_status_t st = lslam_init(L->f, prm, &start, lc->seed);
    if (st != LSLAM_OK) {
        char why[200];
        describe_params_error(why, sizeof(why), prm, st);
        fprintf(stderr, "lslam live: the filter refused its set-up: %s\n", why);
        return -1;
    }
    const lslam_status_t rst = lslam_runner_init(L->rn, L->f, (int64_t)lc->window_ms * 1000);
    if (rst != LSLAM_OK) {
        fprintf(stderr, "lslam live: the runner refused its set-up (window %u ms): %s\n", (unsigned)lc->window_ms,
                lslam_status_str(rst));
        return -1;
    }
    lslam_pipeline_init(L->pl, L->f, L->rn,
                        lc->meta.detector == DETECTOR_REFLECTORS ? LSLAM_DETECTOR_REFLECTORS : LSLAM_DETECTOR_TREES,
                        0.01f, 13u);
    return 0;
}

/* dof = 6: the 6-DoF filter, its runner and pipeline; 0, or -1 said on stderr */
static int setup3(live_t *L, const char *def)
{
    const live_conf_t *lc = L->lc;
    L->f3 = calloc(1, sizeof(*L->f3));
    L->rn3 = calloc(1, sizeof(*L->rn3));
    L->pl3 = calloc(1, sizeof(*L->pl3));
    if (L->f3 == NULL || L->rn3 == NULL || L->pl3 == NULL) {
        fprintf(stderr, "lslam live: out of memory\n");
        return -1;
    }
    lslam_param_error_t why;
    lslam_status_t st = lslam3_params_check(&lc->prm3, &why);
    if (st == LSLAM_OK) st = lslam3_init(L->f3, &lc->prm3, lc->start_p, lc->start_R, lc->seed);
    if (st != LSLAM_OK) {
        char msg[200];
        describe_param_error(msg, sizeof(msg), &why, st);
        fprintf(stderr, "lslam live: %s: the 6-DoF filter refused its set-up: %s\n", def, msg);
        return -1;
    }
    const lslam_status_t rst = lslam3_runner_init(L->rn3, L->f3, (int64_t)lc->window_ms * 1000);
    if (rst != LSLAM_OK) {
        fprintf(stderr, "lslam live: the runner refused its set-up (window %u ms): %s\n", (unsigned)lc->window_ms,
                lslam_status_str(rst));
        return -1;
    }
    lslam3_pipeline_init(L->pl3, L->rn3);
    return 0;
}

/* every particle on the map b (len bytes) from what (a file, an LCM channel): 0, or -1 said */
static int load_map(live_t *L, const uint8_t *b, size_t len, const char *what)
{
    const live_conf_t *lc = L->lc;
    lslam_map_error_t why = LSLAM_MAP_OK;
    const lslam_status_t st = lc->dof == 6 ? lslam3_map_load(L->f3, b, len, &why) : lslam_map_load(L->f, b, len, &why);
    if (st != LSLAM_OK) {
        fprintf(stderr, "lslam live: the filter cannot start on %s: %s\n", what,
                st == LSLAM_ERR_NUMERIC ? lslam_map_error_str(why) : lslam_status_str(st));
        return -1;
    }
    const unsigned n = lc->dof == 6 ? lslam3_landmark_count(L->f3, 0) : lslam_landmark_count(L->f, 0);
    fprintf(stderr, "lslam live: started on the map %s (%u landmarks; %s)\n", what, n,
            live_localises(lc) ? "localising: no new landmarks" : "mapping on");
    return 0;
}

/* map_at_start: every particle on map_file when it exists (said either way); 0, or -1 said */
static int start_on_map(live_t *L)
{
    const live_conf_t *lc = L->lc;
    if (!lc->map_at_start) return 0;
    FILE *fp = fopen(lc->map_file, "rb");
    if (fp == NULL) {
        fprintf(stderr, "lslam live: no map at %s yet: mapping from nothing\n", lc->map_file);
        return 0;
    }
    fclose(fp);
    uint8_t *b = NULL;
    size_t len = 0;
    char err[800];
    if (map_file_read(lc->map_file, &b, &len, err, sizeof(err)) != 0) {
        fprintf(stderr, "lslam live: map_file: %s\n", err);
        return -1;
    }
    const int rc = load_map(L, b, len, lc->map_file);
    free(b);
    return rc;
}

/* map_in_channel: the first map_t there, in the map format, loaded */
typedef struct {
    live_t *L;
    int got;        /* 1 loaded, -1 refused by the filter */
    unsigned bad;   /* messages that do not decode */
} map_wait_t;

static lslam_map_landmark_t g_in_rows[MAP_ROWS];
static uint8_t g_in_map[LSLAM_MAP_HEADER_BYTES + LSLAM_MAP_RECORD3_BYTES * MAP_ROWS];

static void on_map_in(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    map_wait_t *w = user;
    if (w->got != 0) return;
    const uint8_t dim = w->L->lc->dof == 6 ? 3u : 2u;
    const uint16_t cap = (uint16_t)(dim == 3u ? LSLAM3_MAX_LANDMARKS : LSLAM_MAX_LANDMARKS);
    uint16_t n = 0;
    int64_t t = 0;
    const lslam_lcm_result_t r = lslam_lcm_decode_map(rbuf->data, rbuf->data_size, dim, g_in_rows, cap, &n, &t);
    size_t len = 0;
    if (r != LSLAM_LCM_OK || lslam_map_encode(dim, g_in_rows, n, g_in_map, sizeof(g_in_map), &len) != LSLAM_OK) {
        if (w->bad++ < 3) {
            fprintf(stderr, "lslam live: a map_t on %s: %s (dropped)\n", channel,
                    r != LSLAM_LCM_OK ? lslam_lcm_str(r) : "more landmarks than this build holds");
        }
        return;
    }
    char what[128];
    snprintf(what, sizeof(what), "from %s", channel);
    w->got = load_map(w->L, g_in_map, len, what) == 0 ? 1 : -1;
}

/* map_in_channel: wait up to map_wait_ms for a map there (SIGTERM ends the wait); 0 when one
 * loaded or none came and the filter maps (said), -1 said (refused, or none and localising) */
static int wait_for_map(live_t *L)
{
    const live_conf_t *lc = L->lc;
    if (lc->map_in_channel[0] == '\0') return 0;
    map_wait_t w = {L, 0, 0};
    lcm_subscription_t *sub = lcm_subscribe(L->lcm, lc->map_in_channel, on_map_in, &w);
    if (sub == NULL) {
        fprintf(stderr, "lslam live: cannot subscribe to %s\n", lc->map_in_channel);
        return -1;
    }
    fprintf(stderr, "lslam live: waiting up to %u ms for a map on %s\n", lc->map_wait_ms, lc->map_in_channel);
    const double until = mono_s() + (double)lc->map_wait_ms * 1e-3;
    while (w.got == 0 && !g_stop && mono_s() < until) {
        (void)lcm_handle_timeout(L->lcm, 50);
    }
    lcm_unsubscribe(L->lcm, sub);
    if (w.got < 0) return -1;
    if (w.got == 0) {
        fprintf(stderr, "lslam live: no map came on %s in %u ms: %s\n", lc->map_in_channel, lc->map_wait_ms,
                live_localises(lc) ? "localising needs one" : "mapping from nothing");
        return live_localises(lc) ? -1 : 0;
    }
    return 0;
}

/* map_at_exit: the best particle's map to map_file; 0, or -1 said */
static int save_map(const live_t *L)
{
    const live_conf_t *lc = L->lc;
    if (!lc->map_at_exit) return 0;
    char err[1200];
    const int rc = lc->dof == 6 ? map_file_write3(L->f3, lslam3_best_particle(L->f3), lc->map_file, err, sizeof(err))
                                : map_file_write(L->f, lslam_best_particle(L->f), lc->map_file, err, sizeof(err));
    if (rc != 0) {
        fprintf(stderr, "lslam live: map_file: %s\n", err);
        return -1;
    }
    const unsigned n = lc->dof == 6 ? lslam3_landmark_count(L->f3, lslam3_best_particle(L->f3))
                                    : lslam_landmark_count(L->f, lslam_best_particle(L->f));
    fprintf(stderr, "lslam live: saved the map (%u landmarks) to %s\n", n, lc->map_file);
    return 0;
}

/* checkpoint_file: the whole filter (lslam_checkpoint_write); 0, or -1 said */
static int save_checkpoint(live_t *L)
{
    const live_conf_t *lc = L->lc;
    if (lc->checkpoint_file[0] == '\0') return 0;
    const size_t cap = lc->dof == 6 ? lslam3_checkpoint_bytes(L->f3) : lslam_checkpoint_bytes(L->f);
    uint8_t *b = malloc(cap);
    size_t len = 0;
    char err[1200] = "out of memory";
    const int ok = b != NULL &&
                   (lc->dof == 6 ? lslam3_checkpoint_write(L->f3, b, cap, &len) : lslam_checkpoint_write(L->f, b, cap, &len)) ==
                       LSLAM_OK &&
                   file_write_atomic(lc->checkpoint_file, b, len, err, sizeof(err)) == 0;
    free(b);
    if (!ok) {
        fprintf(stderr, "lslam live: checkpoint_file: %s\n", err);
        return -1;
    }
    L->checkpoints++;
    return 0;
}

/* resume: the filter from checkpoint_file when it exists (said either way); 0, or -1 said */
static int resume_from_checkpoint(live_t *L)
{
    const live_conf_t *lc = L->lc;
    if (!lc->resume) return 0;
    FILE *fp = fopen(lc->checkpoint_file, "rb");
    if (fp == NULL) {
        fprintf(stderr, "lslam live: no checkpoint at %s yet: starting afresh\n", lc->checkpoint_file);
        return 0;
    }
    fclose(fp);
    uint8_t *b = NULL;
    size_t len = 0;
    char err[800];
    if (file_read_all(lc->checkpoint_file, &b, &len, err, sizeof(err)) != 0) {
        fprintf(stderr, "lslam live: checkpoint_file: %s\n", err);
        return -1;
    }
    lslam_ckpt_error_t why = LSLAM_CKPT_OK;
    const lslam_filter_kind_t kind = lc->dof == 6 ? L->f3->prm.kind : L->f->prm.kind;
    const uint16_t np = lc->dof == 6 ? L->f3->prm.n_particles : L->f->prm.n_particles;
    const lslam_status_t st = lc->dof == 6 ? lslam3_checkpoint_restore(L->f3, b, len, &why)
                                           : lslam_checkpoint_restore(L->f, b, len, &why);
    free(b);
    if (st != LSLAM_OK) {
        fprintf(stderr, "lslam live: the filter cannot go on from %s: %s\n", lc->checkpoint_file, lslam_ckpt_error_str(why));
        return -1;
    }
    const lslam_filter_kind_t got = lc->dof == 6 ? L->f3->prm.kind : L->f->prm.kind;
    const uint16_t gnp = lc->dof == 6 ? L->f3->prm.n_particles : L->f->prm.n_particles;
    if (got != kind || gnp != np) {
        fprintf(stderr, "lslam live: %s is a checkpoint of %s with %u particles, not the configuration's %s with %u\n",
                lc->checkpoint_file, lslam_filter_name(got), (unsigned)gnp, lslam_filter_name(kind), (unsigned)np);
        return -1;
    }
    const unsigned scans = lc->dof == 6 ? lslam3_counters(L->f3)->scans : lslam_counters(L->f)->scans;
    const uint16_t best = lc->dof == 6 ? lslam3_best_particle(L->f3) : lslam_best_particle(L->f);
    const unsigned n = lc->dof == 6 ? lslam3_landmark_count(L->f3, best) : lslam_landmark_count(L->f, best);
    fprintf(stderr, "lslam live: resumed from %s (%u scans, %u landmarks in the best map)\n", lc->checkpoint_file, scans, n);
    return 0;
}

static const cli_opt_t k_live_opts[] = {
    {"config", 1, "the configuration: a NAME (data/NAME.conf) or a FILE (default live): docs/configuration.md"},
    {"duration", 1, "stop after S seconds (default: run until SIGINT or SIGTERM)"},
    {"quiet", 0, "no summary at the end"},
};

int cmd_live(int argc, char **argv)
{
    const size_t N = NOPT(k_live_opts);
    cli_vals_t v;
    const int rc = cli_parse(argc, argv, "live", "[--config NAME|FILE] [options]", k_live_opts, N, &v);
    if (rc != 0) return rc > 0 ? 0 : 2;
    if (cli_no_positional("live", &v) != 0) return 2;
    char def[700];
    const char *arg = cli_get(&v, k_live_opts, N, "config");
    if (conf_resolve(arg != NULL ? arg : "live", def, sizeof(def)) != 0) {
        fprintf(stderr, "lslam live: --config %s: the path is too long\n", arg);
        return 2;
    }
    double duration = 0.0;
    const char *s = cli_get(&v, k_live_opts, N, "duration");
    if (s != NULL && cli_f64("live", "duration", s, 0.001, 1e9, &duration) != 0) return 2;
    static live_conf_t lc;
    char err[1024];
    if (conf_live(def, &lc, err, sizeof(err)) != 0) {
        fprintf(stderr, "lslam live: %s\n", err);
        return 1;
    }
    live_t L;
    memset(&L, 0, sizeof(L));
    L.lc = &lc;
    L.cap = 1u << 20;
    L.step_ms = malloc(L.cap * sizeof(double));
    L.latency_ms = malloc(L.cap * sizeof(double));
    int ret = 1;
    int can_fd = -1;
    lcm_subscription_t *s1 = NULL, *s2 = NULL, *s3 = NULL;
    lslam_params_t prm;
    memset(&prm, 0, sizeof(prm));
    if (L.step_ms == NULL || L.latency_ms == NULL) {
        fprintf(stderr, "lslam live: out of memory\n");
        goto out;
    }
    if ((lc.dof == 6 ? setup3(&L, def) : setup2(&L, def, &prm)) != 0 || start_on_map(&L) != 0 ||
        resume_from_checkpoint(&L) != 0)
        goto out;
    L.budget_ms = lc.period_ms ? (double)lc.period_ms : (double)lc.scan_period_ms;
    if (lc.gpio_chip[0] != '\0' &&
        lslam_gpio_open(&L.gpio, lc.gpio_chip, lc.gpio_step_line, lc.gpio_trigger_line, err, sizeof(err)) != 0) {
        fprintf(stderr, "lslam live: %s\n", err);
        goto out;
    }
    if (lc.can_interface[0] != '\0') {
        const uint32_t ids[2] = {VEHICLE_CAN_WHEEL_SPEED_FRAME_ID, VEHICLE_CAN_STEERING_FRAME_ID};
        can_fd = lslam_socketcan_open(lc.can_interface, ids, 2, err, sizeof(err));
        if (can_fd < 0) {
            fprintf(stderr, "lslam live: %s\n", err);
            goto out;
        }
    }
    L.lcm = lcm_create(lc.lcm_url[0] ? lc.lcm_url : NULL);
    if (L.lcm == NULL) {
        fprintf(stderr, "lslam live: cannot open LCM at '%s' (for UDP multicast the host needs a route to it)\n",
                lc.lcm_url[0] ? lc.lcm_url : "the default URL");
        goto out;
    }
    if (make_drive(&L, &prm, def) != 0 || publish_drive(&L) != 0) {
        fprintf(stderr, "lslam live: cannot publish the drive's settings on %s\n", lc.drive_channel);
        goto out;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof(sa));
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    if (wait_for_map(&L) != 0) goto out; /* the sensors are read once the filter has its start */
    if (lc.dof == 6) {
        s1 = lcm_subscribe(L.lcm, lc.controls3_channel, on_lcm3, &L);
        s2 = lcm_subscribe(L.lcm, lc.features3d_channel, on_lcm3, &L);
        s3 = lcm_subscribe(L.lcm, lc.points3d_channel, on_lcm3, &L);
    } else {
        s1 = lcm_subscribe(L.lcm, lc.lidar_channel, on_lcm, &L);
        s2 = lcm_subscribe(L.lcm, lc.features_channel, on_lcm, &L);
    }
    lslam_socketcan_stats_t cst;
    memset(&cst, 0, sizeof(cst));
    const double t_start = mono_s();
    L.last_can_s = L.last_laser_s = t_start;
    const double silent_s = (double)lc.sensor_timeout_ms * 1e-3;
    double next_tick = t_start + (double)lc.period_ms * 1e-3;
    const int trig_fd = lslam_gpio_trigger_fd(&L.gpio);
    while (!g_stop) {
        const double now = mono_s();
        if (duration > 0 && now - t_start >= duration) break;
        struct pollfd pfd[3];
        int np = 0;
        pfd[np++] = (struct pollfd){lcm_get_fileno(L.lcm), POLLIN, 0};
        const int ci = can_fd >= 0 ? np : -1;
        if (can_fd >= 0) pfd[np++] = (struct pollfd){can_fd, POLLIN, 0};
        const int ti = trig_fd >= 0 ? np : -1;
        if (trig_fd >= 0) pfd[np++] = (struct pollfd){trig_fd, POLLIN, 0};
        int timeout_ms = 100;
        if (lc.period_ms) {
            const double wait = next_tick - now;
            timeout_ms = wait > 0 ? (int)ceil(wait * 1e3) : 0;
        } else {
            /* wake when the earliest held sample's window is over */
            const int64_t due = runner_next_due(&L);
            if (due != INT64_MAX) {
                const int64_t wait_us = due - wall_us();
                timeout_ms = wait_us <= 0 ? 0 : wait_us >= 100000 ? 100 : (int)((wait_us + 999) / 1000);
            }
        }
        const int pr = poll(pfd, (nfds_t)np, timeout_ms);
        if (pr < 0 && errno != EINTR) {
            fprintf(stderr, "lslam live: poll: %s\n", strerror(errno));
            goto out;
        }
        if (pr > 0 && (pfd[0].revents & POLLIN)) lcm_handle_timeout(L.lcm, 0);
        if (ci >= 0 && (pfd[ci].revents & (POLLIN | POLLERR))) {
            lslam_can_frame_t fr;
            int64_t t;
            int r;
            while ((r = lslam_socketcan_read(can_fd, &fr, &t, &cst)) == 1) {
                (void)lslam_pipeline_can(L.pl, &fr, t);
                L.last_can_s = mono_s();
            }
            if (r < 0) {
                fprintf(stderr, "lslam live: reading %s: %s\n", lc.can_interface, strerror(errno));
                goto out;
            }
        }
        if (silent_s > 0.0) {
            const double t_now = mono_s();
            if (lc.dof == 6) {
                watch("control message (controls3_t) on LCM", L.last_can_s, t_now, silent_s, &L.can_silent,
                      &L.can_silences);
                watch("scan message on LCM", L.last_laser_s, t_now, silent_s, &L.laser_silent, &L.laser_silences);
            } else {
                if (can_fd >= 0)
                    watch("CAN frame on the CAN interface", L.last_can_s, t_now, silent_s, &L.can_silent,
                          &L.can_silences);
                watch("laser message on LCM", L.last_laser_s, t_now, silent_s, &L.laser_silent, &L.laser_silences);
            }
        }
        /* scans and never an odometry sample: the filter sees the vehicle stand still - say it once */
        if (!L.no_odometry_said && scans_in(&L) >= 5 && odometry_fed(&L) == 0 &&
            (lc.dof == 6 ? L.pl3->cnt.controls == 0 : L.pl->can.cnt.samples == 0)) {
            L.no_odometry_said = 1;
            char why[120];
            if (lc.dof == 6) snprintf(why, sizeof(why), "no controls3_t message on %s", lc.controls3_channel);
            else snprintf(why, sizeof(why), "%s", can_fd < 0 ? "no CAN interface configured"
                                                              : "no wheel-speed frame of data/vehicle.dbc on CAN");
            fprintf(stderr, "lslam live: %u scans and no odometry sample yet (%s): the filter sees the vehicle stand "
                            "still\n", scans_in(&L), why);
        }
        runner_set_time(&L, wall_us());
        if (ti >= 0) {
            if (pfd[ti].revents & POLLIN) {
                int64_t te;
                (void)lslam_gpio_trigger_read(&L.gpio, &te);
                step(&L, 0); /* the sync pulse sets the rate */
            }
        } else if (lc.period_ms) {
            if (mono_s() >= next_tick) {
                step(&L, 0);
                next_tick += (double)lc.period_ms * 1e-3;
            }
        } else {
            step(&L, 0); /* each scan as it becomes due */
        }
    }
    step(&L, 1); /* what is still held */
    ret = save_map(&L) == 0 && save_checkpoint(&L) == 0 ? 0 : 1;
    if (!cli_has(&v, k_live_opts, N, "quiet")) {
        const stats_times_t tm = stats_times(L.step_ms, L.n_steps);
        const stats_times_t lt = stats_times(L.latency_ms, L.n_lat);
        const lslam_runner_counters_t *r = lc.dof == 6 ? lslam3_runner_counters(L.rn3) : lslam_runner_counters(L.rn);
        const unsigned controls = lc.dof == 6 ? lslam3_counters(L.f3)->controls : lslam_counters(L.f)->controls;
        const unsigned scans = lc.dof == 6 ? lslam3_counters(L.f3)->scans : lslam_counters(L.f)->scans;
        printf("live: %s%s, %u particles, %.1f s; %u odometry samples, %u scans; published %zu poses, %zu maps\n",
               lc.dof == 6 ? "6-DoF " : "", lc.filter, lc.particles, mono_s() - t_start, controls, scans, L.poses,
               L.maps);
        if (lc.checkpoint_file[0] != '\0') printf("  checkpoints written: %zu (%s)\n", L.checkpoints, lc.checkpoint_file);
        printf("  step: median %.4f ms, p99 %.4f ms, max %.4f ms against a %.0f ms budget: margin (step / budget) "
               "p99 %.4f, max %.4f; %zu overruns\n", tm.median, tm.p99, tm.max, L.budget_ms, tm.p99 / L.budget_ms,
               tm.max / L.budget_ms, L.overruns);
        printf("  latency from a scan's arrival to its pose: median %.4f ms, p99 %.4f ms (%zu scans)\n", lt.median,
               lt.p99, L.n_lat);
        if (lc.dof == 6) {
            const lslam3_counters_t *c3 = lslam3_counters(L.f3);
            printf("  LCM: %zu messages, %zu malformed, %u bad controls, %u observations beyond a scan's room; runner: "
                   "%u late, %u duplicates, %u full, %u forced, %u refused; filter: %u numeric faults, %u weight "
                   "resets\n", L.lcm_msgs, L.lcm_bad, L.pl3->cnt.bad_controls, L.pl3->cnt.obs_dropped, r->late,
                   r->duplicates, r->full, r->forced, r->refused, c3->numeric_faults, c3->weight_resets);
            printf("  filter: %u matched, %u updates, %u new landmarks, %u ignored, %u frozen, %u re-entered, %u "
                   "resamples\n", c3->matched, c3->updates, c3->new_landmarks, c3->ignored, c3->frozen, c3->reentered,
                   c3->resamples);
            float p[3], R[9];
            (void)lslam3_estimate(L.f3, p, R);
            printf("  final position %.3f %.3f %.3f; %u landmarks in the first particle\n", (double)p[0], (double)p[1],
                   (double)p[2], lslam3_landmark_count(L.f3, 0));
            printf("  silent sensors (no input for %u ms): controls %zu times, scans %zu times\n", lc.sensor_timeout_ms,
                   L.can_silences, L.laser_silences);
        } else {
            printf("  CAN: %u frames (%u refused by the decoder, %u short reads, %u bad length); LCM: %zu messages, "
                   "%zu malformed; runner: %u late, %u duplicates, %u full, %u forced, %u refused\n",
                   L.pl->can.cnt.frames, L.pl->cnt.can_refused, cst.short_reads, cst.bad_dlc, L.lcm_msgs, L.lcm_bad,
                   r->late, r->duplicates, r->full, r->forced, r->refused);
            printf("  silent sensors (no input for %u ms): CAN %zu times, laser %zu times\n", lc.sensor_timeout_ms,
                   L.can_silences, L.laser_silences);
        }
    }
out:
    if (s1) lcm_unsubscribe(L.lcm, s1);
    if (s2) lcm_unsubscribe(L.lcm, s2);
    if (s3) lcm_unsubscribe(L.lcm, s3);
    if (L.lcm) lcm_destroy(L.lcm);
    if (can_fd >= 0) close(can_fd);
    lslam_gpio_close(&L.gpio);
    free(L.f);
    free(L.rn);
    free(L.pl);
    free(L.f3);
    free(L.rn3);
    free(L.pl3);
    free(L.step_ms);
    free(L.latency_ms);
    free(L.drive_msg);
    return ret;
}
