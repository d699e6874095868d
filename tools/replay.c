/* lslam convert and lslam replay: a drive as the vehicle records it - a candump log of the CAN
 * bus (frames encoded with data/vehicle.dbc) and an LCM event log of the laser - and its replay
 * through exactly the decoders, pipeline and runner of the live process (ports/). */
#include <errno.h>
#include <inttypes.h>
#include <lcm/eventlog.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "common.h"
#include "conf.h"
#include "replay.h"
#include "run.h"

#include "lslam/checkpoint.h"
#include "lslam/mapio.h"
#include "mapfile.h"
#include "replay3.h"
#include "log3.h"
#include "starry.h"

#include "can/candump.h"
#include "lcm/lcm_msgs.h"
#include "lslam_msg_drive_t.h"
#include "lslam_msg_features_t.h"
#include "lslam_msg_planar_lidar_t.h"
#include "pipeline.h"

#define NOPT(a) (sizeof(a) / sizeof((a)[0]))

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- convert ------------------------------------------------------------------------------ */
static const cli_opt_t k_convert_opts[] = {
    {"dataset", 1, "victoria-park or car-park; starry-night (6-DoF) with --events only"},
    {"log", 1, "a log directory written by 'lslam sim' (or give it as the one argument); a 6-DoF one with --events only"},
    {"can", 1, "the candump log to write (required)"},
    {"lcm", 1, "the LCM event log to write (required)"},
    {"iface", 1, "the CAN interface name in the candump log (default can0)"},
    {"events", 1, "also write the drive as the firmware test image reads it (docs/log-format.md)"},
    {"lidar-channel", 1, "LCM channel of the laser scans (default LIDAR)"},
    {"features-channel", 1, "LCM channel of the scans given as features (default FEATURES)"},
    DATASET_OPTS,
};

/* one LCM event at t_us */
static int write_event(lcm_eventlog_t *log, const char *channel, int64_t t_us, void *data, int len)
{
    lcm_eventlog_event_t ev;
    memset(&ev, 0, sizeof(ev));
    ev.timestamp = t_us;
    ev.channellen = (int32_t)strlen(channel);
    ev.channel = (char *)channel;
    ev.datalen = len;
    ev.data = data;
    return lcm_eventlog_write_event(log, &ev);
}

int drive_text(const drive_log_t *g, char **text)
{
    lslam_params_t prm;
    run_params_for_log(g, LSLAM_FILTER_LSLAM, 1, &prm);
    const double start[3] = {g->meta.start_x, g->meta.start_y, g->meta.start_phi};
    size_t len = 0;
    FILE *fp = open_memstream(text, &len);
    if (fp == NULL) return -1;
    const int w = conf_write_drive(fp, &g->meta, &prm, start);
    if (fclose(fp) != 0 || w != 0) {
        free(*text);
        *text = NULL;
        return -1;
    }
    return 0;
}

/* the drive's settings as the log's first event (drive_t) */
static int write_drive(lcm_eventlog_t *log, const drive_log_t *g, const char *source, int64_t t_us)
{
    char *text = NULL;
    if (drive_text(g, &text) != 0) return -1;
    lslam_msg_drive_t m = {t_us, (char *)source, text};
    const int len = lslam_msg_drive_t_encoded_size(&m);
    void *buf = malloc((size_t)len);
    int rc = -1;
    if (buf != NULL && lslam_msg_drive_t_encode(buf, 0, len, &m) == len) {
        rc = write_event(log, LSLAM_DRIVE_CHANNEL, t_us, buf, len);
    }
    free(buf);
    free(text);
    return rc;
}

int convert_log(const drive_log_t *g, const char *source, const char *can_path, const char *lcm_path,
                const char *iface, const char *lidar_ch, const char *feat_ch, convert_info_t *info, char *err,
                size_t errlen)
{
    memset(info, 0, sizeof(*info));
    if (g->meta.vehicle.motion != LSLAM_MOTION_CAR) {
        snprintf(err, errlen, "the vehicle reports (v, omega): the CAN database (data/vehicle.dbc) carries a car's "
                              "wheel speed and steering only");
        return -1;
    }
    FILE *can = fopen(can_path, "w");
    if (can == NULL) {
        snprintf(err, errlen, "cannot write %s: %s", can_path, strerror(errno));
        return -1;
    }
    lcm_eventlog_t *lcm = lcm_eventlog_create(lcm_path, "w");
    if (lcm == NULL) {
        fclose(can);
        snprintf(err, errlen, "cannot write %s", lcm_path);
        return -1;
    }
    const lslam_scan_format_t fmt = lslam_scan_format_acfr();
    const uint32_t rmask = (1u << fmt.range_bits) - 1u;
    uint8_t counter[2] = {0, 0};
    static float ranges[LSLAM_MAX_BEAMS], intens[LSLAM_MAX_BEAMS];
    static float fr[LSLAM_LCM_MAX_FEATURES], fb[LSLAM_LCM_MAX_FEATURES], fs[LSLAM_LCM_MAX_FEATURES];
    static uint8_t buf[64 * 1024];
    int rc = 0;
    if (write_drive(lcm, g, source, g->n_ev > 0 && g->ev[0].t_us > 0 ? g->ev[0].t_us : 0) != 0) {
        snprintf(err, errlen, "cannot write the LCM log %s", lcm_path);
        rc = -1;
    }
    for (size_t i = 0; i < g->n_ev && rc == 0; i++) {
        const log_event_t *e = &g->ev[i];
        if (e->t_us < 0) {
            snprintf(err, errlen, "event %zu: negative time %" PRId64 " us (a candump log cannot hold it)", i, e->t_us);
            rc = -1;
            break;
        }
        if (e->kind == 'C') {
            lslam_can_frame_t st, ws;
            if (lslam_can_odom_encode(e->v_mps, e->u1, counter, &st, &ws) != 0) {
                snprintf(err, errlen, "event %zu: speed %g m/s or steering %g rad outside data/vehicle.dbc's ranges", i,
                         (double)e->v_mps, (double)e->u1);
                rc = -1;
                break;
            }
            char line[128];
            const int a = lslam_candump_format(line, sizeof(line), e->t_us, iface, &st);
            if (a < 0 || fputs(line, can) < 0) rc = -1;
            const int b = lslam_candump_format(line, sizeof(line), e->t_us, iface, &ws);
            if (b < 0 || fputs(line, can) < 0) rc = -1;
            info->frames += 2;
            continue;
        }
        int len;
        if (e->n_beams > 0) {
            for (uint16_t k = 0; k < e->n_beams; k++) {
                const uint16_t w = g->raw[e->raw_first + k];
                ranges[k] = (float)(w & rmask) * fmt.range_scale_m;
                intens[k] = (float)(w >> fmt.range_bits);
            }
            lslam_msg_planar_lidar_t m = {e->t_us, e->n_beams, ranges, e->n_beams, intens, fmt.first_bearing_rad,
                                      fmt.step_rad};
            len = lslam_msg_planar_lidar_t_encode(buf, 0, (int)sizeof(buf), &m);
            if (len < 0 || write_event(lcm, lidar_ch, e->t_us, buf, len) != 0) rc = -1;
            info->lidar++;
        } else {
            if (e->n_obs > LSLAM_LCM_MAX_FEATURES) {
                snprintf(err, errlen, "event %zu: %u features, more than a features_t message holds (%d)", i,
                         e->n_obs, LSLAM_LCM_MAX_FEATURES);
                rc = -1;
                break;
            }
            for (uint16_t k = 0; k < e->n_obs; k++) {
                fr[k] = g->obs[e->obs_first + k].range_m;
                fb[k] = g->obs[e->obs_first + k].bearing_rad;
                fs[k] = 0.0f;
            }
            lslam_msg_features_t m = {e->t_us, e->n_obs, fr, fb, fs};
            len = lslam_msg_features_t_encode(buf, 0, (int)sizeof(buf), &m);
            if (len < 0 || write_event(lcm, feat_ch, e->t_us, buf, len) != 0) rc = -1;
            info->features++;
        }
        if (rc != 0) snprintf(err, errlen, "event %zu: cannot write the LCM log %s", i, lcm_path);
    }
    if (rc == 0 && ferror(can)) {
        snprintf(err, errlen, "cannot write %s", can_path);
        rc = -1;
    }
    if (fclose(can) != 0 && rc == 0) {
        snprintf(err, errlen, "cannot write %s: %s", can_path, strerror(errno));
        rc = -1;
    }
    lcm_eventlog_destroy(lcm);
    if (rc != 0) { /* no half-written output left behind */
        remove(can_path);
        remove(lcm_path);
    }
    return rc;
}

/* the drive as the firmware test image reads it (ports/cortex-m4/qemu/replay_main.c): "LSEV2",
 * the start pose and the filter's settings as float32 (docs/log-format.md), then per event 'C'
 * t(int64) v s or 'O' t n(uint16) n x (range, bearing); little-endian */
static int write_events(const drive_log_t *g, const char *path, char *err, size_t errlen)
{
    FILE *fp = fopen(path, "wb");
    if (fp == NULL) {
        snprintf(err, errlen, "cannot write %s: %s", path, strerror(errno));
        return -1;
    }
    const log_meta_t *m = &g->meta;
    const float hdr[18] = {(float)m->start_x, (float)m->start_y, (float)m->start_phi, m->vehicle.L_m, m->vehicle.H_m,
                           m->vehicle.a_m, m->vehicle.b_m, (float)m->sigma_v, (float)m->sigma_steer, (float)m->sigma_range,
                           (float)m->sigma_bearing, (float)m->max_range, (float)m->fov, (float)m->gate_chi2,
                           (float)(m->new_chi2 >= m->gate_chi2 ? m->new_chi2 : m->gate_chi2),
                           (float)(m->retire_misses * 65536u + m->promote_hits * 256u + m->delete_misses),
                           (float)m->band_new_scans, m->band_new_scans > 0 ? (float)m->band_new_sep_m : 0.0f};
    fwrite("LSEV2", 1, 5, fp);
    fwrite(hdr, sizeof(float), 18, fp);
    for (size_t i = 0; i < g->n_ev; i++) {
        const log_event_t *e = &g->ev[i];
        fputc(e->kind, fp);
        fwrite(&e->t_us, sizeof(int64_t), 1, fp);
        if (e->kind == 'C') {
            fwrite(&e->v_mps, sizeof(float), 1, fp);
            fwrite(&e->u1, sizeof(float), 1, fp);
        } else {
            fwrite(&e->n_obs, sizeof(uint16_t), 1, fp);
            for (uint16_t k = 0; k < e->n_obs; k++) {
                fwrite(&g->obs[e->obs_first + k].range_m, sizeof(float), 1, fp);
                fwrite(&g->obs[e->obs_first + k].bearing_rad, sizeof(float), 1, fp);
            }
        }
    }
    if (fclose(fp) != 0) {
        snprintf(err, errlen, "cannot write %s", path);
        remove(path);
        return -1;
    }
    return 0;
}

int cmd_convert(int argc, char **argv)
{
    const size_t N = NOPT(k_convert_opts);
    cli_vals_t v;
    const int rc = cli_parse(argc, argv, "convert", "(--dataset NAME | --log DIR) --can F.log --lcm F.lcmlog [options]",
                             k_convert_opts, N, &v);
    if (rc != 0) return rc > 0 ? 0 : 2;
    const char *ds = cli_get(&v, k_convert_opts, N, "dataset");
    const char *can = cli_get(&v, k_convert_opts, N, "can");
    const char *lcm = cli_get(&v, k_convert_opts, N, "lcm");
    const char *logdir = cli_get(&v, k_convert_opts, N, "log");
    if (logdir == NULL && v.n_pos == 1) logdir = v.pos[0];
    const char *events = cli_get(&v, k_convert_opts, N, "events");
    const int starry = ds != NULL && strcmp(ds, "starry-night") == 0;
    if (starry || (logdir != NULL && ds == NULL && v.n_pos <= 1 && log3_is(logdir))) {
        /* a 6-DoF drive: its LCM form (controls3_t and the scans; no CAN frame carries its
         * controls) and/or the firmware test image's file */
        if ((events == NULL && lcm == NULL) || can != NULL || v.n_pos > (logdir != NULL ? 1 : 0)) {
            fprintf(stderr, "lslam convert: %s is a 6-DoF drive: give --lcm F.lcmlog and/or --events F (its controls "
                            "travel over LCM, not CAN: no --can)\n", starry ? ds : logdir);
            return 2;
        }
        drive3_t d3;
        log3_meta_t m3;
        starry_t sn;
        memset(&sn, 0, sizeof(sn));
        lslam3_params_t prm3;
        char err3[1024];
        const drive3_t *dp;
        if (starry) {
            const char *root = cli_get(&v, k_convert_opts, N, "data");
            if (starry_read(root ? root : conf_data_root(), &sn, err3, sizeof(err3)) != 0) {
                fprintf(stderr, "lslam convert: %s\n", err3);
                return 1;
            }
            starry_params(&sn, &prm3);
            dp = &sn.d;
        } else {
            if (log3_read_dir(&d3, &m3, logdir, err3, sizeof(err3)) != 0) {
                fprintf(stderr, "lslam convert: %s\n", err3);
                return 1;
            }
            log3_params(&d3, &m3, &prm3);
            dp = &d3;
        }
        int wr = 0;
        if (lcm != NULL) {
            wr = convert3_lcm(dp, &prm3, starry ? ds : logdir, lcm, err3, sizeof(err3));
            if (wr != 0) {
                fprintf(stderr, "lslam convert: %s\n", err3);
                remove(lcm);
            } else {
                printf("wrote %s (the 6-DoF drive over LCM: %zu steps of controls3_t on %s, %zu observations as %s on "
                       "%s, its settings as drive_t on %s)\nreplay it: lslam replay --lcm %s\n", lcm, dp->n,
                       LSLAM_CONTROLS3_CHANNEL, dp->n_obs, dp->pts != NULL ? "points3d_t" : "features3d_t",
                       dp->pts != NULL ? LSLAM_POINTS3D_CHANNEL : LSLAM_FEATURES3D_CHANNEL, LSLAM_DRIVE_CHANNEL, lcm);
            }
        }
        if (wr == 0 && events != NULL) {
            wr = drive3_write_events(dp, &prm3, events, err3, sizeof(err3));
            if (wr != 0) {
                fprintf(stderr, "lslam convert: %s\n", err3);
                remove(events);
            } else {
                printf("wrote %s (the 6-DoF drive for the firmware test image: %zu steps, %zu observations)\n", events,
                       dp->n, dp->n_obs);
            }
        }
        if (starry) starry_free(&sn);
        else drive3_free(&d3);
        return wr != 0;
    }
    if (can == NULL || lcm == NULL || (ds == NULL) == (logdir == NULL) || v.n_pos > 1 || (v.n_pos == 1 && ds)) {
        fprintf(stderr, "lslam convert: give --can F.log and --lcm F.lcmlog, and --dataset NAME or --log DIR\n");
        return 2;
    }
    const char *iface = cli_get(&v, k_convert_opts, N, "iface");
    const char *lch = cli_get(&v, k_convert_opts, N, "lidar-channel");
    const char *fch = cli_get(&v, k_convert_opts, N, "features-channel");
    drive_log_t g;
    char err[1024];
    if (ds != NULL) {
        dataset_info_t info;
        const int lr = load_dataset("convert", ds, &v, k_convert_opts, N, &g, &info);
        if (lr != 0) return lr == -2 ? 2 : 1;
    } else if (log_read_dir(&g, logdir, err, sizeof(err)) != 0) {
        fprintf(stderr, "lslam convert: %s\n", err);
        return 1;
    }
    convert_info_t ci;
    const int r = convert_log(&g, ds != NULL ? ds : logdir, can, lcm, iface ? iface : "can0", lch ? lch : "LIDAR",
                              fch ? fch : "FEATURES", &ci, err, sizeof(err));
    if (r != 0) {
        fprintf(stderr, "lslam convert: %s\n", err);
        log_free(&g);
        return 1;
    }
    printf("wrote %s (%zu CAN frames) and %s (%zu laser scans, %zu feature scans)\n", can, ci.frames, lcm, ci.lidar,
           ci.features);
    if (events != NULL) {
        if (write_events(&g, events, err, sizeof(err)) != 0) {
            fprintf(stderr, "lslam convert: %s\n", err);
            log_free(&g);
            return 1;
        }
        printf("wrote %s (the drive for the firmware test image)\n", events);
    }
    printf("replay it: lslam replay --can %s --lcm %s\n  (the drive's settings and its start pose %.17g,%.17g,%.17g are "
           "in the LCM log: drive_t on %s)\n", can, lcm, g.meta.start_x, g.meta.start_y, g.meta.start_phi,
           LSLAM_DRIVE_CHANNEL);
    log_free(&g);
    return 0;
}

/* ---- replay -------------------------------------------------------------------------------- */
static const cli_opt_t k_replay_opts[] = {
    {"can", 1, "candump log of the CAN bus (can-utils format)"},
    {"lcm", 1, "LCM event log of the laser"},
    {"config", 1, "the vehicle and filter settings: data/NAME.conf (default victoria-park)"},
    {"filter", 1, "lslam (default), lslam-exact, lslam-paper, fastslam1, fastslam2"},
    {"particles", 1, "particles (default 20)"},
    {"seed", 1, "filter seed (default 1)"},
    {"start", 1, "start pose 'X,Y,PHI' [m, m, rad] (default 0,0,0; lslam convert prints the drive's)"},
    {"window-ms", 1, "the runner's latency window (default 50)"},
    {"lidar-channel", 1, "LCM channel of the laser scans (default LIDAR)"},
    {"features-channel", 1, "LCM channel of feature scans (default FEATURES)"},
    {"realtime", 0, "feed the logs at their recorded pace (default: as fast as possible)"},
    {"trajectory", 1, "write the estimate after every scan (TUM)"},
    {"trace", 1, "write the particle set after every scan (the columns of lslam run --trace; NEES nan: no truth here)"},
    {"json", 1, "write the run's JSON (the schema of lslam run --json; errors null: no truth here)"},
    {"map", 1, "start every particle on this map file (a drive live ran on a map needs it)"},
    {"localise", 0, "with --map: no new landmarks (a drive live ran localising says so itself)"},
    {"save-map", 1, "write the best particle's map at the end as a map file (docs/maps.md; lslam map show F)"},
    {"checkpoint-every", 1, "write the replay's checkpoint (the filter, the runner, the logs' places) every N-th scan"},
    {"checkpoint", 1, "the replay's checkpoint file (with --checkpoint-every; docs/maps.md)"},
    {"resume", 1, "go on from a replay's checkpoint: the onboard path as it was and the logs after that place"},
    FILTER_TUNING_OPTS,
};


int replay_lcm_next(lcm_in_t *in, lcm_eventlog_event_t **ev, char *err, size_t errlen)
{
    const long at = ftell(in->log->f);
    *ev = lcm_eventlog_read_next_event(in->log);
    if (*ev == NULL) {
        if (at == in->size) return 0;
        if (in->events == 0) {
            snprintf(err, errlen, "%s: not an LCM event log (no whole event in its %ld bytes)", in->path, in->size);
        } else {
            snprintf(err, errlen, "%s: offset %ld: the log is cut short or damaged there: its last %ld bytes are no "
                     "whole LCM event (%zu events before them were replayed)", in->path, at, in->size - at, in->events);
        }
        return -1;
    }
    /* sync word, event number, time, two lengths, then the channel and the data */
    const long len = 28L + (long)(*ev)->channellen + (long)(*ev)->datalen;
    const long start = ftell(in->log->f) - len;
    if (start != at) {
        snprintf(err, errlen, "%s: offset %ld: %ld bytes that are no LCM event before the event at offset %ld",
                 in->path, at, start - at, start);
        lcm_eventlog_free_event(*ev);
        *ev = NULL;
        return -1;
    }
    in->events++;
    in->last_at = at;
    return 1;
}

/* the next CAN frame of the candump log: 1, 0 at the end, -1 on a bad line (err FILE:LINE). A
 * last line that is bad and has no newline is a log cut short (candump killed): 0, with the cut
 * said in *cut (cut_len) */
static int next_frame(FILE *fp, const char *path, size_t *line, char **buf, size_t *cap, int64_t *t,
                      lslam_can_frame_t *f, char *err, size_t errlen, char *cut, size_t cut_len)
{
    for (;;) {
        const ssize_t n = getline(buf, cap, fp);
        if (n < 0) return 0;
        (*line)++;
        char iface[16];
        const lslam_candump_result_t r = lslam_candump_parse(*buf, (size_t)n, t, iface, f);
        if (r == LSLAM_CANDUMP_EMPTY) continue;
        if (r != LSLAM_CANDUMP_OK && (*buf)[n - 1] != '\n' && *line > 1) {
            const size_t k = strlen(cut); /* after what is already said (the other log's cut) */
            snprintf(cut + k, cut_len - k, "%s%s:%zu: the log ends inside this line (cut short): replayed up to it",
                     k ? "; " : "", path, *line);
            return 0;
        }
        if (r != LSLAM_CANDUMP_OK) {
            snprintf(err, errlen, "%s:%zu: %s", path, *line, lslam_candump_str(r));
            return -1;
        }
        return 1;
    }
}

int replay_find_drive(const char *lcm_path, const char *channel, live_conf_t *lc, char *source, size_t source_cap,
                      char *err, size_t errlen)
{
    lcm_eventlog_t *log = lcm_eventlog_create(lcm_path, "r");
    if (log == NULL) {
        snprintf(err, errlen, "cannot read %s: %s", lcm_path, strerror(errno));
        return -1;
    }
    int rc = 0;
    size_t events = 0;
    lcm_eventlog_event_t *ev;
    while (rc == 0 && (ev = lcm_eventlog_read_next_event(log)) != NULL) {
        events++;
        if (strcmp(ev->channel, channel) == 0) {
            lslam_msg_drive_t m;
            char label[600];
            snprintf(label, sizeof(label), "%s: event %" PRId64 " (drive_t on %s)", lcm_path, ev->eventnum, channel);
            if (lslam_msg_drive_t_decode(ev->data, 0, ev->datalen, &m) != ev->datalen) {
                snprintf(err, errlen, "%s: not a drive_t", label);
                rc = -1;
            } else {
                rc = conf_live_text(label, m.config, lc, err, errlen) == 0 ? 1 : -1;
                snprintf(source, source_cap, "%s", m.source);
                lslam_msg_drive_t_decode_cleanup(&m);
            }
        }
        lcm_eventlog_free_event(ev);
    }
    if (events == 0) {
        const long size = fseek(log->f, 0, SEEK_END) == 0 ? ftell(log->f) : -1;
        if (size == 0) snprintf(err, errlen, "%s: empty: no LCM event in it", lcm_path);
        else snprintf(err, errlen, "%s: not an LCM event log (no whole event in its %ld bytes)", lcm_path, size);
        rc = -1;
    }
    lcm_eventlog_destroy(log);
    return rc;
}

/* A planar replay's checkpoint state (replay.h: the framing): the two logs' places, the pipeline,
 * the replay's counters - the same build's bytes. Written where the replay stands between two
 * inputs (every sample then due fed), so that the resumed one goes on with the same calls. */
typedef struct {
    int64_t can_off;      /* the CAN log's position after its lookahead line */
    uint64_t line_no;
    int32_t have_can;     /* the lookahead frame: 1 held, 0 the log's end */
    int64_t ct;
    lslam_can_frame_t cf;
    int64_t lcm_off;      /* the lookahead event's offset, -1 past the LCM log's end */
    uint64_t lcm_events;  /* events read before it */
    uint64_t scans;       /* scans fed so far (the checkpoints' count) */
    size_t lcm_bad, lcm_other, lcm_drive;
    uint32_t filter_refused;
    char input_error[512]; /* a cut already met in a log */
    lslam_pipeline_t pl;  /* its filter and runner pointers set again at the resume */
} rp_state_t;

uint8_t *replay_ckpt_frame(uint32_t dim, const void *st, size_t st_len, size_t lf, size_t lr, uint8_t **fck,
                           uint8_t **rck, size_t *len)
{
    *len = 16u + st_len + 4u + lf + 4u + lr;
    uint8_t *b = malloc(*len);
    if (b == NULL) return NULL;
    memcpy(b, "LSRP", 4);
    const uint32_t head[3] = {1u, dim, (uint32_t)st_len};
    memcpy(b + 4, head, sizeof(head));
    memcpy(b + 16, st, st_len);
    const uint32_t l32[2] = {(uint32_t)lf, (uint32_t)lr};
    memcpy(b + 16u + st_len, &l32[0], 4);
    memcpy(b + 16u + st_len + 4u + lf, &l32[1], 4);
    *fck = b + 16u + st_len + 4u;
    *rck = b + 16u + st_len + 8u + lf;
    return b;
}

int replay_ckpt_parts(const uint8_t *b, size_t len, uint32_t dim, void *st, size_t st_len, const uint8_t **fck,
                      size_t *lf, const uint8_t **rck, size_t *lr, char *err, size_t errlen)
{
    uint32_t head[3] = {0, 0, 0}, l1 = 0, l2 = 0;
    if (len >= 16u) memcpy(head, b + 4, sizeof(head));
    if (len < 16u || memcmp(b, "LSRP", 4) != 0 || head[0] != 1u) {
        snprintf(err, errlen, "not a replay's checkpoint (written by lslam replay --checkpoint-every)");
        return -1;
    }
    if (head[1] != dim) {
        snprintf(err, errlen, "a checkpoint of a %s replay, not of this %s drive", head[1] == 3u ? "6-DoF" : "planar",
                 dim == 3u ? "6-DoF" : "planar");
        return -1;
    }
    if (head[2] != st_len || len < 16u + st_len + 8u) {
        snprintf(err, errlen, "a replay's checkpoint of another build (its state's size), or cut short");
        return -1;
    }
    memcpy(st, b + 16, st_len);
    memcpy(&l1, b + 16u + st_len, 4);
    if (len >= 16u + st_len + 8u + (size_t)l1) memcpy(&l2, b + 16u + st_len + 4u + l1, 4);
    if (len != 16u + st_len + 8u + (size_t)l1 + l2) {
        snprintf(err, errlen, "the replay's checkpoint is cut short or has bytes after it");
        return -1;
    }
    *fck = b + 16u + st_len + 4u;
    *lf = l1;
    *rck = b + 16u + st_len + 8u + l1;
    *lr = l2;
    return 0;
}

int replay_ckpt_save(const char *path, uint32_t dim, const void *st, size_t st_len, const void *f, const void *r,
                     char *err, size_t errlen)
{
    const size_t lf = dim == 3u ? lslam3_checkpoint_bytes(f) : lslam_checkpoint_bytes(f);
    const size_t lr = dim == 3u ? lslam3_runner_checkpoint_bytes() : lslam_runner_checkpoint_bytes();
    uint8_t *fck = NULL, *rck = NULL;
    size_t len = 0, got = 0;
    uint8_t *b = replay_ckpt_frame(dim, st, st_len, lf, lr, &fck, &rck, &len);
    const int ok = b != NULL &&
                   (dim == 3u ? lslam3_checkpoint_write(f, fck, lf, &got) : lslam_checkpoint_write(f, fck, lf, &got)) ==
                       LSLAM_OK &&
                   (dim == 3u ? lslam3_runner_checkpoint_write(r, rck, lr, &got)
                              : lslam_runner_checkpoint_write(r, rck, lr, &got)) == LSLAM_OK;
    const int rc = ok ? file_write_atomic(path, b, len, err, errlen) : -1;
    if (!ok) snprintf(err, errlen, "cannot write the replay's checkpoint");
    free(b);
    return rc;
}

int replay_ckpt_load(const uint8_t *b, size_t len, uint32_t dim, void *st, size_t st_len, void *f, void *r, char *err,
                     size_t errlen)
{
    const uint8_t *fck = NULL, *rck = NULL;
    size_t lf = 0, lr = 0;
    if (replay_ckpt_parts(b, len, dim, st, st_len, &fck, &lf, &rck, &lr, err, errlen) != 0) return -1;
    lslam_filter_t *f2 = f;
    lslam3_filter_t *f3 = f;
    const lslam_filter_kind_t kind = dim == 3u ? f3->prm.kind : f2->prm.kind;
    const uint16_t np = dim == 3u ? f3->prm.n_particles : f2->prm.n_particles;
    lslam_ckpt_error_t why = LSLAM_CKPT_OK;
    const int ok = dim == 3u ? lslam3_checkpoint_restore(f3, fck, lf, &why) == LSLAM_OK &&
                                   lslam3_runner_checkpoint_restore(r, f3, rck, lr, &why) == LSLAM_OK
                             : lslam_checkpoint_restore(f2, fck, lf, &why) == LSLAM_OK &&
                                   lslam_runner_checkpoint_restore(r, f2, rck, lr, &why) == LSLAM_OK;
    if (!ok) {
        snprintf(err, errlen, "the checkpoint cannot go on here: %s", lslam_ckpt_error_str(why));
        return -1;
    }
    const lslam_filter_kind_t got = dim == 3u ? f3->prm.kind : f2->prm.kind;
    const uint16_t gnp = dim == 3u ? f3->prm.n_particles : f2->prm.n_particles;
    if (got != kind || gnp != np) {
        snprintf(err, errlen, "the checkpoint is of %s with %u particles, not the replay asked for",
                 lslam_filter_name(got), (unsigned)gnp);
        return -1;
    }
    return 0;
}

int replay_logs(const replay_opts_t *o, lslam_filter_t *f, run_result_t *res, replay_info_t *info, char *err,
                size_t errlen)
{
    memset(res, 0, sizeof(*res));
    memset(info, 0, sizeof(*info));
    const lslam_pose_t start = {(float)o->start[0], (float)o->start[1], (float)o->start[2]};
    lslam_status_t st = lslam_init(f, &o->prm, &start, o->seed);
    if (st != LSLAM_OK) {
        char why[200];
        describe_params_error(why, sizeof(why), &o->prm, st);
        snprintf(err, errlen, "the filter refused its set-up: %s", why);
        return -1;
    }
    if (o->keep != NULL && o->keep->map != NULL) {
        lslam_map_error_t why = LSLAM_MAP_OK;
        st = lslam_map_load(f, o->keep->map, o->keep->map_len, &why);
        if (st != LSLAM_OK) {
            snprintf(err, errlen, "the filter cannot start on the map: %s",
                     st == LSLAM_ERR_NUMERIC ? lslam_map_error_str(why) : lslam_status_str(st));
            return -1;
        }
    }
    FILE *can = fopen(o->can_path, "r");
    if (can == NULL) {
        snprintf(err, errlen, "cannot read %s: %s", o->can_path, strerror(errno));
        return -1;
    }
    lcm_eventlog_t *lcm = lcm_eventlog_create(o->lcm_path, "r");
    struct stat sb;
    if (lcm == NULL || fstat(fileno(lcm->f), &sb) != 0) {
        snprintf(err, errlen, "cannot read %s: %s", o->lcm_path, strerror(errno));
        if (lcm != NULL) lcm_eventlog_destroy(lcm);
        fclose(can);
        return -1;
    }
    lcm_in_t in = {lcm, o->lcm_path, (long)sb.st_size, 0, 0};
    lslam_runner_t *rn = calloc(1, sizeof(*rn));
    lslam_pipeline_t *pl = calloc(1, sizeof(*pl));
    lslam_lidar_msg_t *lm = calloc(1, sizeof(*lm));
    lslam_features_msg_t *fm = calloc(1, sizeof(*fm));
    size_t cap_steps = 1024;
    res->step_ms = malloc(cap_steps * sizeof(double));
    const size_t np = o->prm.n_particles;
    trace_buf_t tb = {NULL, NULL, NULL, NULL};
    const int trace_nomem = o->trace != NULL && trace_buf_alloc(&tb, (uint16_t)np) != 0;
    char *line = NULL;
    size_t line_cap = 0, line_no = 0;
    lcm_eventlog_event_t *ev = NULL;
    int rc = -1;
    if (rn == NULL || pl == NULL || lm == NULL || fm == NULL || res->step_ms == NULL ||
        trace_nomem) {
        snprintf(err, errlen, "out of memory");
        goto out;
    }
    if (o->trace != NULL) eval_trace_header(o->trace);
    const lslam_status_t rst = lslam_runner_init(rn, f, o->window_us);
    if (rst != LSLAM_OK) {
        snprintf(err, errlen, "the runner refused its set-up (window %lld us): %s", (long long)o->window_us,
                 lslam_status_str(rst));
        goto out;
    }
    lslam_pipeline_init(pl, f, rn, o->detector, 0.01f, 13u);
    int64_t ct = 0;
    lslam_can_frame_t cf;
    memset(&cf, 0, sizeof(cf));
    int have_can = 0;
    const keep_opts_t *kp = o->keep;
    rp_state_t rp;
    memset(&rp, 0, sizeof(rp));
    if (kp != NULL && kp->resume != NULL) {
        /* the filter, the runner, the pipeline and the two logs' places as the checkpoint has them */
        if (replay_ckpt_load(kp->resume, kp->resume_len, 2u, &rp, sizeof(rp), f, rn, err, errlen) != 0) goto out;
        *pl = rp.pl;
        pl->f = f;
        pl->runner = rn;
        line_no = (size_t)rp.line_no;
        have_can = rp.have_can;
        ct = rp.ct;
        cf = rp.cf;
        info->lcm_bad = rp.lcm_bad;
        info->lcm_other = rp.lcm_other;
        info->lcm_drive = rp.lcm_drive;
        info->filter_refused = rp.filter_refused;
        memcpy(info->input_error, rp.input_error, sizeof(info->input_error));
        info->input_error[sizeof(info->input_error) - 1] = '\0';
        if (fseeko(can, (off_t)rp.can_off, SEEK_SET) != 0 || (rp.lcm_off >= 0 && fseek(lcm->f, (long)rp.lcm_off, SEEK_SET) != 0)) {
            snprintf(err, errlen, "the logs are shorter than the checkpoint's places in them: not the logs it was written on");
            goto out;
        }
        in.events = (size_t)rp.lcm_events;
        if (rp.lcm_off >= 0 && replay_lcm_next(&in, &ev, err, errlen) != 1) goto out;
    } else {
        have_can = next_frame(can, o->can_path, &line_no, &line, &line_cap, &ct, &cf, err, errlen, info->input_error,
                              sizeof(info->input_error));
        if (have_can < 0) goto out;
        if (have_can == 0) {
            snprintf(err, errlen, "%s: no CAN frame in it (an empty candump log)", o->can_path);
            goto out;
        }
        if (in.size == 0) {
            snprintf(err, errlen, "%s: empty: no LCM event in it", o->lcm_path);
            goto out;
        }
        /* a log damaged at its start is refused; one cut short later is replayed up to the cut */
        if (replay_lcm_next(&in, &ev, err, errlen) != 1) goto out;
    }
    uint64_t scans_all = rp.scans; /* scans fed, the resumed-from part's too */
    const double wall0 = now_s();
    int64_t log0 = INT64_MIN;
    double acc = 0.0;
    size_t resampled = 0;
    while (have_can == 1 || ev != NULL) {
        /* the earlier of the two logs; at equal times the laser first (as the dataset readers) */
        const int take_lcm = ev != NULL && (have_can != 1 || ev->timestamp <= ct);
        const int64_t t_arrive = take_lcm ? ev->timestamp : ct;
        if (log0 == INT64_MIN) log0 = t_arrive;
        if (o->realtime) {
            const double due = wall0 + (double)(t_arrive - log0) * 1e-6;
            const double wait = due - now_s();
            if (wait > 0) {
                struct timespec ts = {(time_t)wait, (long)((wait - floor(wait)) * 1e9)};
                nanosleep(&ts, NULL);
            }
        }
        const double t0 = now_s();
        if (take_lcm) {
            const int is_lidar = strcmp(ev->channel, o->lidar_channel) == 0;
            const int is_feat = strcmp(ev->channel, o->features_channel) == 0;
            if (is_lidar || is_feat) {
                const lslam_lcm_result_t dr = is_lidar ? lslam_lcm_decode_lidar(ev->data, (size_t)ev->datalen, lm)
                                                       : lslam_lcm_decode_features(ev->data, (size_t)ev->datalen, fm);
                if (dr != LSLAM_LCM_OK) {
                    info->lcm_bad++;
                } else if (is_lidar) {
                    (void)lslam_pipeline_lidar(pl, lm, ev->timestamp);
                } else {
                    (void)lslam_pipeline_features(pl, fm, ev->timestamp);
                }
            } else if (o->drive_channel != NULL && strcmp(ev->channel, o->drive_channel) == 0) {
                info->lcm_drive++;
            } else {
                info->lcm_other++;
            }
            lcm_eventlog_free_event(ev);
            char cut[sizeof(info->input_error)];
            if (replay_lcm_next(&in, &ev, cut, sizeof(cut)) < 0) {
                ev = NULL;
                const size_t k = strlen(info->input_error); /* both logs' cuts are said */
                snprintf(info->input_error + k, sizeof(info->input_error) - k, "%s%s", k ? "; " : "", cut);
            }
        } else {
            (void)lslam_pipeline_can(pl, &cf, ct);
            have_can = next_frame(can, o->can_path, &line_no, &line, &line_cap, &ct, &cf, err, errlen, info->input_error,
                                  sizeof(info->input_error));
            if (have_can < 0) goto out;
        }
        acc += now_s() - t0;
        /* feed what is due (at the end: everything) */
        for (;;) {
            lslam_runner_event_t re;
            const double t1 = now_s();
            const int fed = (have_can == 1 || ev != NULL) ? lslam_runner_next(rn, &re) : lslam_runner_drain(rn, &re);
            if (!fed) break;
            acc += now_s() - t1;
            if (re.status != LSLAM_OK) {
                info->filter_refused++;
                continue;
            }
            if (re.kind != LSLAM_SAMPLE_SCAN) continue;
            lslam_pose_t est;
            if (lslam_estimate(f, &est, NULL) != LSLAM_OK) continue;
            if (res->steps == cap_steps) {
                cap_steps *= 2;
                double *p = realloc(res->step_ms, cap_steps * sizeof(double));
                if (p == NULL) {
                    snprintf(err, errlen, "out of memory");
                    goto out;
                }
                res->step_ms = p;
            }
            res->step_ms[res->steps++] = acc * 1e3;
            res->total_s += acc;
            acc = 0.0;
            resampled += re.rep.resampled;
            scans_all++;
            if (o->trace != NULL) {
                run_trace_line(o->trace, f, (uint16_t)np, re.t_us, &re.rep, est.phi_rad, NAN, &tb);
            }
            if (o->trajectory != NULL) {
                const double h = 0.5 * (double)est.phi_rad;
                fprintf(o->trajectory, "%.6f %.6f %.6f 0 0 0 %.9f %.9f\n", (double)re.t_us * 1e-6, (double)est.x_m,
                        (double)est.y_m, sin(h), cos(h));
            }
        }
        /* between two inputs, every sample then due fed: the place a checkpoint goes on from */
        if (kp != NULL && kp->checkpoint_every != 0u && scans_all / kp->checkpoint_every != rp.scans / kp->checkpoint_every &&
            (have_can == 1 || ev != NULL)) {
            rp.can_off = (int64_t)ftello(can);
            rp.line_no = line_no;
            rp.have_can = have_can;
            rp.ct = ct;
            rp.cf = cf;
            rp.lcm_off = ev != NULL ? (int64_t)in.last_at : -1;
            rp.lcm_events = ev != NULL ? in.events - 1u : in.events;
            rp.scans = scans_all;
            rp.lcm_bad = info->lcm_bad;
            rp.lcm_other = info->lcm_other;
            rp.lcm_drive = info->lcm_drive;
            rp.filter_refused = info->filter_refused;
            memcpy(rp.input_error, info->input_error, sizeof(rp.input_error));
            rp.pl = *pl;
            rp.pl.f = NULL;
            rp.pl.runner = NULL;
            if (replay_ckpt_save(kp->checkpoint, 2u, &rp, sizeof(rp), f, rn, err, errlen) != 0) goto out;
        }
    }
    info->lcm_events = in.events;
    info->runner = *lslam_runner_counters(rn);
    if (info->runner.odometry_fed == 0) {
        snprintf(err, errlen, "%s: no odometry sample in its %u CAN frames (%u of other units' ids; data/vehicle.dbc "
                 "has the wheel speed and steering frames)", o->can_path, pl->can.cnt.frames, pl->cnt.can_foreign);
        goto out;
    }
    if (info->runner.scans_fed == 0) {
        snprintf(err, errlen, "%s: no laser scan on channel %s or %s in its %zu events", o->lcm_path, o->lidar_channel,
                 o->features_channel, in.events);
        goto out;
    }
    res->pos_err_mean = res->pos_err_max = res->pos_err_final = res->feat_err_mean = NAN;
    res->feat_err_aligned_mean = res->ospa_m = NAN; /* no truth */
    res->assoc = (eval_assoc_t){NAN, NAN, 0, 0, 0};
    res->nees_mean = res->nees_median = NAN;
    res->resample_pct = res->steps ? 100.0 * (double)resampled / (double)res->steps : 0.0;
    res->cnt = *lslam_counters(f);
    res->p_detect = f->prm.p_detect; /* the settings the report names, as the filter ran them */
    res->p_redetect = f->prm.p_redetect;
    res->band_new_scans = f->prm.band_new_scans;
    res->band_new_sep_m = f->prm.band_new_sep_m;
    res->landmarks = run_map_count(f, lslam_best_particle(f));
    info->can = pl->can.cnt;
    info->pipeline = pl->cnt;
    rc = 0;
out:
    if (ev != NULL) lcm_eventlog_free_event(ev);
    trace_buf_free(&tb);
    free(line);
    free(rn);
    free(pl);
    free(lm);
    free(fm);
    fclose(can);
    lcm_eventlog_destroy(lcm);
    return rc;
}

int cmd_replay(int argc, char **argv)
{
    const size_t N = NOPT(k_replay_opts);
    cli_vals_t v;
    const int rc = cli_parse(argc, argv, "replay", "--can F.log --lcm F.lcmlog [options]", k_replay_opts, N, &v);
    if (rc != 0) return rc > 0 ? 0 : 2;
    if (cli_no_positional("replay", &v) != 0) return 2;
    replay_opts_t o;
    memset(&o, 0, sizeof(o));
    o.can_path = cli_get(&v, k_replay_opts, N, "can");
    o.lcm_path = cli_get(&v, k_replay_opts, N, "lcm");
    if (o.lcm_path != NULL && replay3_is(o.lcm_path)) {
        return replay3_cmd(o.lcm_path, &v, k_replay_opts, N); /* a 6-DoF drive: all of it over LCM */
    }
    if (o.lcm_path != NULL && o.can_path == NULL) { /* say what the file is, not only what is missing */
        char why[900];
        const int st = replay3_not_6dof(o.lcm_path, why, sizeof(why));
        fprintf(stderr, "lslam replay: %s\n", why);
        return st;
    }
    if (o.can_path == NULL || o.lcm_path == NULL) {
        fprintf(stderr, "lslam replay: give --can F.log and --lcm F.lcmlog\n");
        return 2;
    }
    /* the settings: --config (a name or a file: a dataset's or the live process's), else the ones
     * the log carries (drive_t, written by convert and by live); never a silent default */
    const char *cfg = cli_get(&v, k_replay_opts, N, "config");
    static live_conf_t lc;
    char err[1024];
    char used[1400];
    if (cfg != NULL) {
        char path[700];
        int is_ds = 0;
        if (conf_resolve(cfg, path, sizeof(path)) != 0) {
            fprintf(stderr, "lslam replay: --config %s: the path is too long\n", cfg);
            return 2;
        }
        if (conf_any(path, &lc, &is_ds, err, sizeof(err)) != 0) {
            fprintf(stderr, "lslam replay: %s\n", err);
            return 1;
        }
        snprintf(used, sizeof(used), "%s (--config; %s)", path, is_ds ? "a dataset's settings" : "a live configuration");
    } else {
        char source[256];
        const int fd = replay_find_drive(o.lcm_path, LSLAM_DRIVE_CHANNEL, &lc, source, sizeof(source), err, sizeof(err));
        if (fd < 0) {
            fprintf(stderr, "lslam replay: %s\n", err);
            return 1;
        }
        if (fd == 0) {
            fprintf(stderr, "lslam replay: %s carries no drive settings (no lslam_msg.drive_t on %s: lslam convert and "
                            "lslam live record one): give --config NAME|FILE (victoria-park, car-park, planar-paper, "
                            "live, or a file)\n", o.lcm_path, LSLAM_DRIVE_CHANNEL);
            return 1;
        }
        snprintf(used, sizeof(used), "the log's own (drive_t from %s)", source);
    }
    drive_log_t g;
    memset(&g, 0, sizeof(g));
    g.meta = lc.meta;
    o.detector = g.meta.detector == DETECTOR_REFLECTORS ? LSLAM_DETECTOR_REFLECTORS : LSLAM_DETECTOR_TREES;
    const char *s = cli_get(&v, k_replay_opts, N, "filter");
    lslam_filter_kind_t kind = LSLAM_FILTER_LSLAM;
    if (lslam_filter_parse(s != NULL ? s : lc.filter, &kind) != LSLAM_OK) {
        fprintf(stderr, "lslam replay: unknown filter '%s'\n", s != NULL ? s : lc.filter);
        return 2;
    }
    uint64_t u = lc.particles;
    if ((s = cli_get(&v, k_replay_opts, N, "particles")) && cli_u64("replay", "particles", s, 1, LSLAM_MAX_PARTICLES, &u))
        return 2;
    run_params_for_log(&g, kind, (uint16_t)u, &o.prm);
    o.prm.max_updates = (uint16_t)lc.max_updates;
    o.prm.joint_compat = (uint8_t)lc.joint_compat;
    if (apply_tuning("replay", &v, k_replay_opts, N, &o.prm) != 0) return 2;
    o.seed = lc.seed;
    if ((s = cli_get(&v, k_replay_opts, N, "seed")) && cli_u64("replay", "seed", s, 0, UINT64_MAX, &o.seed)) return 2;
    memcpy(o.start, lc.start, sizeof(o.start));
    if ((s = cli_get(&v, k_replay_opts, N, "start")) != NULL) {
        size_t k = 0;
        if (cli_f64_list("replay", "start", s, -1e7, 1e7, o.start, 3, &k) != 0 || k != 3) {
            fprintf(stderr, "lslam replay: --start: give 'X,Y,PHI'\n");
            return 2;
        }
    }
    uint64_t wms = lc.window_ms;
    if ((s = cli_get(&v, k_replay_opts, N, "window-ms")) && cli_u64("replay", "window-ms", s, 0, 60000, &wms)) return 2;
    o.window_us = (int64_t)wms * 1000;
    o.realtime = cli_has(&v, k_replay_opts, N, "realtime");
    o.lidar_channel = (s = cli_get(&v, k_replay_opts, N, "lidar-channel")) ? s : lc.lidar_channel;
    o.features_channel = (s = cli_get(&v, k_replay_opts, N, "features-channel")) ? s : lc.features_channel;
    o.drive_channel = LSLAM_DRIVE_CHANNEL;
    printf("config: %s\n  detector %s, %s, %u particles, seed %" PRIu64 ", start %.6g,%.6g,%.6g, window %u ms, "
           "max_updates %u, channels %s (laser), %s (features)\n", used,
           o.detector == LSLAM_DETECTOR_REFLECTORS ? "reflectors" : "trees", lslam_filter_name(kind), (unsigned)u, o.seed,
           o.start[0], o.start[1], o.start[2], (unsigned)wms, (unsigned)o.prm.max_updates, o.lidar_channel,
           o.features_channel);
    keep_opts_t keep;
    const int krc = keep_opts_parse("replay", &v, k_replay_opts, N, &keep);
    if (krc != 0) return krc;
    o.prm.localise = (uint8_t)(lc.localise || keep.localise);
    if (o.prm.localise && keep.map == NULL && keep.resume == NULL) { /* a checkpoint has its map */
        fprintf(stderr, "lslam replay: its settings say localise = 1: the drive localises on a map: give it with --map F\n");
        return 2;
    }
    o.keep = &keep;
    const char *tp = cli_get(&v, k_replay_opts, N, "trajectory");
    const char *jp = cli_get(&v, k_replay_opts, N, "json");
    if (tp != NULL && (o.trajectory = fopen(tp, "w")) == NULL) {
        fprintf(stderr, "lslam replay: cannot write %s: %s\n", tp, strerror(errno));
        keep_opts_free(&keep);
        return 1;
    }
    const char *trp = cli_get(&v, k_replay_opts, N, "trace");
    if (trp != NULL && (o.trace = fopen(trp, "w")) == NULL) {
        fprintf(stderr, "lslam replay: cannot write %s: %s\n", trp, strerror(errno));
        if (o.trajectory) fclose(o.trajectory);
        keep_opts_free(&keep);
        return 1;
    }
    lslam_filter_t *f = filter_alloc();
    if (f == NULL) {
        if (o.trace) fclose(o.trace);
        if (o.trajectory) fclose(o.trajectory);
        keep_opts_free(&keep);
        return 1;
    }
    run_result_t r;
    replay_info_t info;
    int rr = replay_logs(&o, f, &r, &info, err, sizeof(err));
    if (o.trace != NULL && fclose(o.trace) != 0 && rr == 0) {
        snprintf(err, sizeof(err), "cannot write %s", trp);
        rr = -1;
    }
    if (o.trajectory != NULL && fclose(o.trajectory) != 0 && rr == 0) {
        fprintf(stderr, "lslam replay: cannot write %s\n", tp);
        run_result_free(&r);
        free(f);
        keep_opts_free(&keep);
        return 1;
    }
    if (rr != 0) {
        fprintf(stderr, "lslam replay: %s\n", err);
        run_result_free(&r);
        free(f);
        keep_opts_free(&keep);
        return 1;
    }
    print_run_summary(stdout, lslam_filter_name(kind), (unsigned)u, &r, NAN);
    const lslam_can_odom_counters_t *c = &info.can;
    const lslam_runner_counters_t *q = &info.runner;
    printf("  CAN: %u frames, %u odometry samples, %u steering; %u of other units (ids not in data/vehicle.dbc: %u "
           "standard, %u extended; passed by); refused: %u bad length, %u error, %u remote, %u out of range, %u "
           "invalid, %u time backwards, %u no steering, %u stale; %u counter gaps\n", c->frames, c->samples,
           c->steering, info.pipeline.can_foreign, c->unknown_id, c->extended, c->bad_length, c->error_frames,
           c->remote, c->out_of_range, c->invalid, c->time_backwards, c->no_steering, c->stale, c->counter_gaps);
    printf("  laser: %u scans through the detector, %u feature scans, %u refused by the detector, %u features over "
           "capacity; LCM: %zu events (%zu drive settings), %zu malformed, %zu on other channels\n", info.pipeline.lidar_scans,
           info.pipeline.feature_scans, info.pipeline.bad_scans, info.pipeline.obs_dropped, info.lcm_events, info.lcm_drive,
           info.lcm_bad, info.lcm_other);
    printf("  runner: %u odometry and %u scans fed; %u late, %u duplicates, %u full, %u forced, %u refused by the "
           "filter\n", q->odometry_fed, q->scans_fed, q->late, q->duplicates, q->full, q->forced, q->refused);
    int ret = 0;
    if (jp != NULL) {
        FILE *fp = fopen(jp, "w");
        if (fp == NULL) {
            fprintf(stderr, "lslam replay: cannot write %s: %s\n", jp, strerror(errno));
            ret = 1;
        } else {
            json_run(fp, lslam_filter_name(kind), (unsigned)u, &r, NAN);
            fputc('\n', fp);
            if (fclose(fp) != 0) ret = 1;
        }
    }
    /* input the decoders or the runner refused is an error of the run: say so, exit non-zero */
    const uint32_t refused = info.pipeline.can_refused + info.pipeline.bad_scans + info.pipeline.push_refused +
                             info.pipeline.bad_time +
                             (uint32_t)info.lcm_bad + info.filter_refused;
    if (refused > 0) {
        fprintf(stderr, "lslam replay: %u inputs were refused (counters above)\n", refused);
        ret = 1;
    }
    if (info.input_error[0] != '\0') {
        fprintf(stderr, "lslam replay: %s\n", info.input_error);
        ret = 1;
    }
    const uint32_t lost = exact_lost(kind, r.cnt.pool_full, r.cnt.dense_full);
    if (lost > 0u) ret = exact_refuse("replay", 2, "this drive", lost, 1, 1);
    char serr[700];
    if (keep.save_map != NULL && map_file_write(f, lslam_best_particle(f), keep.save_map, serr, sizeof(serr)) != 0) {
        fprintf(stderr, "lslam replay: --save-map: %s\n", serr);
        ret = 1;
    }
    run_result_free(&r);
    free(f);
    keep_opts_free(&keep);
    return ret;
}
