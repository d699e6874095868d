/* The 6-DoF drive on the onboard path: convert to an LCM event log, replay through the port
 * layer (replay3.h). */
#include "replay3.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <lcm/eventlog.h>

#include "common.h"
#include "drive3.h"
#include "trace.h"
#include "lcm/lcm_msgs.h"
#include "lslam/checkpoint.h"
#include "lslam/mapio.h"
#include "lslam/runner3.h"
#include "lslam_msg_controls3_t.h"
#include "lslam_msg_drive_t.h"
#include "lslam_msg_features3d_t.h"
#include "lslam_msg_points3d_t.h"
#include "mapfile.h"
#include "params3.h"
#include "pipeline.h"
#include "replay.h"

/* ---- the options ------------------------------------------------------------------------- */

static const char *const k_names3[] = {"lslam", "lslam-exact", "fastslam1", "fastslam2"};
static const lslam_filter_kind_t k_kinds3[] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_EXACT, LSLAM_FILTER_FASTSLAM1,
                                               LSLAM_FILTER_FASTSLAM2};

static int filter_index(const cli_vals_t *v, const cli_opt_t *spec, size_t n)
{
    const char *s = cli_get(v, spec, n, "filter");
    if (s == NULL) return 0;
    for (int i = 0; i < 4; i++) {
        if (strcmp(s, k_names3[i]) == 0) return i;
    }
    return -1;
}

const char *drive3_filter_name(const cli_vals_t *v, const cli_opt_t *spec, size_t n)
{
    const int k = filter_index(v, spec, n);
    return k < 0 ? "?" : k_names3[k];
}

int drive3_check_options(const char *cmd, const char *what, const cli_vals_t *v, const cli_opt_t *spec, size_t n)
{
    if (filter_index(v, spec, n) < 0) {
        fprintf(stderr, "lslam %s: %s: the 6-DoF filters built so far: lslam (default), lslam-exact, fastslam1, "
                        "fastslam2\n", cmd, what);
        return 2;
    }
    lslam3_params_t checked; /* the 6-DoF tuning options checked before anything is allocated */
    lslam3_params_default(&checked);
    if (apply_tuning3(cmd, v, spec, n, &checked) != 0) return 2;
    /* the planar filters' options do not apply (yet) to the 6-DoF filter: refused, not ignored */
    static const char *const planar_only[] = {"ci-split", "slip",
                                              "weigh-ignored", "cond",
                                              "smooth", "batch-noise", "landmarks",
                                              "smoothed-trajectory", "batch-trajectory", "detections", "laser",
                                              "duration", "max-range", "steer-cal", "noise-v", "noise-steer-deg",
                                              "noise-range", "noise-bearing-deg", "config", "start", "can",
                                              "lidar-channel", "features-channel", "realtime",
                                              "standstill", "standstill-rate"};
    for (size_t i = 0; i < sizeof(planar_only) / sizeof(planar_only[0]); i++) {
        if (cli_has(v, spec, n, planar_only[i]) || cli_get(v, spec, n, planar_only[i]) != NULL) {
            fprintf(stderr, "lslam %s: --%s does not apply to %s (the planar filters' option)\n", cmd, planar_only[i],
                    what);
            return 2;
        }
    }
    uint64_t u;
    const char *s;
    if ((s = cli_get(v, spec, n, "particles")) && cli_u64(cmd, "particles", s, 1, LSLAM_MAX_PARTICLES, &u)) return 2;
    if ((s = cli_get(v, spec, n, "seed")) && cli_u64(cmd, "seed", s, 0, UINT64_MAX, &u)) return 2;
    if ((s = cli_get(v, spec, n, "proposal")) && cli_u64(cmd, "proposal", s, 0, 1, &u)) return 2;
    return 0;
}

void drive3_apply_options(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, lslam3_params_t *prm,
                          uint64_t *seed)
{
    uint64_t np = 20, u = 0;
    const char *s;
    if ((s = cli_get(v, spec, n, "particles")) != NULL) (void)cli_u64(cmd, "particles", s, 1, LSLAM_MAX_PARTICLES, &np);
    *seed = 1;
    if ((s = cli_get(v, spec, n, "seed")) != NULL) (void)cli_u64(cmd, "seed", s, 0, UINT64_MAX, seed);
    prm->n_particles = (uint16_t)np;
    prm->known_association = (uint8_t)cli_has(v, spec, n, "known-assoc");
    prm->kind = k_kinds3[filter_index(v, spec, n)];
    (void)apply_tuning3(cmd, v, spec, n, prm); /* checked */
    if ((s = cli_get(v, spec, n, "proposal")) != NULL && cli_u64(cmd, "proposal", s, 0, 1, &u) == 0) {
        prm->rotation_proposal = (uint8_t)u;
    }
}

/* ---- convert ------------------------------------------------------------------------------ */

static int write_ev(lcm_eventlog_t *log, const char *channel, int64_t t_us, void *data, int len)
{
    lcm_eventlog_event_t ev;
    memset(&ev, 0, sizeof(ev));
    ev.timestamp = t_us;
    ev.channellen = (int32_t)strlen(channel);
    ev.channel = (char *)(uintptr_t)channel;
    ev.datalen = len;
    ev.data = data;
    return lcm_eventlog_write_event(log, &ev);
}

int convert3_lcm(const drive3_t *d, const lslam3_params_t *prm, const char *source, const char *path, char *err,
                 size_t errlen)
{
    lcm_eventlog_t *log = lcm_eventlog_create(path, "w");
    if (log == NULL) {
        snprintf(err, errlen, "cannot write %s: %s", path, strerror(errno));
        return -1;
    }
    static uint8_t buf[1 << 16];
    static char text[8192];
    float p0[3], R0[9];
    for (int i = 0; i < 3; i++) p0[i] = (float)(d->has_truth ? d->p[0][i] : d->start_p[i]);
    for (int i = 0; i < 9; i++) R0[i] = (float)(d->has_truth ? d->R[0][i] : d->start_R[i]);
    params3_text(prm, p0, R0, text, sizeof(text));
    int rc = 0;
    {
        lslam_msg_drive_t m = {d->n > 0 ? d->t_us[0] : 0, (char *)(uintptr_t)source, text};
        const int len = lslam_msg_drive_t_encode(buf, 0, (int)sizeof(buf), &m);
        if (len < 0 || write_ev(log, LSLAM_DRIVE_CHANNEL, m.utime, buf, len) != 0) rc = -1;
    }
    static float r[LSLAM_LCM_MAX_FEATURES], a[LSLAM_LCM_MAX_FEATURES], e[LSLAM_LCM_MAX_FEATURES];
    static float pos[LSLAM_LCM_MAX_FEATURES][3], cov[LSLAM_LCM_MAX_FEATURES][6];
    static float *pp[LSLAM_LCM_MAX_FEATURES], *cp[LSLAM_LCM_MAX_FEATURES];
    static int32_t id[LSLAM_LCM_MAX_FEATURES];
    for (size_t k = 0; k < d->n && rc == 0; k++) {
        const int64_t t = d->t_us[k];
        const float *u = d->u[k];
        lslam_msg_controls3_t c;
        memset(&c, 0, sizeof(c));
        c.utime = t;
        if (d->motion == LSLAM3_MOTION_AIRPLANE) {
            c.velocity[0] = u[0];
            c.rates[0] = u[1];
            c.rates[1] = u[2];
        } else {
            memcpy(c.velocity, u, sizeof(c.velocity));
            memcpy(c.rates, &u[3], sizeof(c.rates));
        }
        int len = lslam_msg_controls3_t_encode(buf, 0, (int)sizeof(buf), &c);
        if (len < 0 || write_ev(log, LSLAM_CONTROLS3_CHANNEL, t, buf, len) != 0) {
            rc = -1;
            break;
        }
        const uint16_t n = d->count[k];
        if (n == 0u) continue;
        if (n > LSLAM_LCM_MAX_FEATURES) {
            snprintf(err, errlen, "step %zu: %u observations, more than a message holds (%d)", k + 1, (unsigned)n,
                     LSLAM_LCM_MAX_FEATURES);
            rc = -2;
            break;
        }
        if (d->pts != NULL) {
            const lslam3_point_t *o = &d->pts[d->first[k]];
            for (uint16_t q = 0; q < n; q++) {
                memcpy(pos[q], o[q].z, sizeof(pos[q]));
                memcpy(cov[q], o[q].Q, sizeof(cov[q]));
                pp[q] = pos[q];
                cp[q] = cov[q];
                id[q] = o[q].id == LSLAM_ID_UNKNOWN ? -1 : (int32_t)o[q].id;
            }
            lslam_msg_points3d_t m = {t, n, pp, cp, id};
            len = lslam_msg_points3d_t_encode(buf, 0, (int)sizeof(buf), &m);
            if (len < 0 || write_ev(log, LSLAM_POINTS3D_CHANNEL, t, buf, len) != 0) rc = -1;
        } else {
            const lslam3_obs_t *o = &d->sph[d->first[k]];
            for (uint16_t q = 0; q < n; q++) {
                r[q] = o[q].range_m;
                a[q] = o[q].az_rad;
                e[q] = o[q].el_rad;
                id[q] = o[q].id == LSLAM_ID_UNKNOWN ? -1 : (int32_t)o[q].id;
            }
            lslam_msg_features3d_t m = {t, n, r, a, e, id};
            len = lslam_msg_features3d_t_encode(buf, 0, (int)sizeof(buf), &m);
            if (len < 0 || write_ev(log, LSLAM_FEATURES3D_CHANNEL, t, buf, len) != 0) rc = -1;
        }
    }
    if (rc == -1) snprintf(err, errlen, "cannot write the LCM log %s", path);
    lcm_eventlog_destroy(log);
    return rc == 0 ? 0 : -1;
}

/* ---- replay ------------------------------------------------------------------------------- */

/* the first event: a 6-DoF drive's settings? 1 with its text (malloc'd) and source */
static int first_drive3(const char *path, char **text, char *source, size_t cap)
{
    lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
    if (log == NULL) return 0;
    int rc = 0;
    lcm_eventlog_event_t *ev = lcm_eventlog_read_next_event(log);
    if (ev != NULL && strcmp(ev->channel, LSLAM_DRIVE_CHANNEL) == 0) {
        lslam_msg_drive_t m;
        if (lslam_msg_drive_t_decode(ev->data, 0, ev->datalen, &m) == ev->datalen) {
            if (strncmp(m.config, "dof 6\n", 6) == 0) {
                rc = 1;
                if (text != NULL) *text = strdup(m.config);
                if (source != NULL) snprintf(source, cap, "%s", m.source);
            }
            lslam_msg_drive_t_decode_cleanup(&m);
        }
    }
    if (ev != NULL) lcm_eventlog_free_event(ev);
    lcm_eventlog_destroy(log);
    return rc;
}

int replay3_is(const char *path)
{
    return first_drive3(path, NULL, NULL, 0);
}

int replay3_not_6dof(const char *path, char *err, size_t errlen)
{
    struct stat sb;
    if (stat(path, &sb) != 0) {
        snprintf(err, errlen, "cannot read %s: %s", path, strerror(errno));
        return 1;
    }
    if (sb.st_size == 0) {
        snprintf(err, errlen, "%s: empty: no LCM event in it", path);
        return 1;
    }
    lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
    lcm_eventlog_event_t *ev = log != NULL ? lcm_eventlog_read_next_event(log) : NULL;
    const int any = ev != NULL;
    if (ev != NULL) lcm_eventlog_free_event(ev);
    if (log != NULL) lcm_eventlog_destroy(log);
    if (!any) {
        snprintf(err, errlen, "%s: not an LCM event log (no whole event in its %lld bytes)", path, (long long)sb.st_size);
        return 1;
    }
    snprintf(err, errlen, "%s does not begin with a 6-DoF drive's settings: a planar drive's LCM log needs its CAN "
                          "log too (--can F.log)", path);
    return 2;
}

typedef struct {
    lslam3_filter_t f;
    lslam3_runner_t r;
    lslam3_pipeline_t pl;
    lslam_controls3_msg_t c;
    lslam_features3d_msg_t fm;
    lslam_points3d_msg_t pm;
    FILE *trace; /* --trace (may be NULL): the particle set after every scan */
    trace_buf_t tb; /* its scratch */
} replay3_state_t;

/* every due sample fed; a filter's refusal said once per kind */
static int feed3(replay3_state_t *st, int drain, uint32_t *refused)
{
    lslam_runner_event_t ev;
    while ((drain ? lslam3_runner_drain(&st->r, &ev) : lslam3_runner_next(&st->r, &ev)) == 1) {
        if (ev.status != LSLAM_OK) {
            if ((*refused)++ < 3)
                fprintf(stderr, "lslam replay: the filter refused the %s at t = %.6f s: %s\n",
                        ev.kind == LSLAM_SAMPLE_SCAN ? "scan" : "control", (double)ev.t_us * 1e-6,
                        lslam_status_str(ev.status));
        } else if (ev.kind == LSLAM_SAMPLE_SCAN && st->trace != NULL) {
            float p[3], R[9];
            (void)lslam3_estimate(&st->f, p, R);
            drive3_trace_step(st->trace, &st->f, st->f.prm.n_particles, ev.t_us, &ev.rep, R, NAN, &st->tb);
        }
    }
    return 0;
}

/* a 6-DoF replay's checkpoint state (replay.h: the framing): the place after the last event read,
 * the time whose samples are being fed, the pipeline, the counters - this build's bytes */
typedef struct {
    int64_t lcm_off;
    uint64_t lcm_events, events, bad, steps, scans;
    uint32_t refused;
    int64_t t_open;
    lslam3_pipeline_t pl; /* its runner pointer set again at the resume */
} rp3_state_t;

int replay3_cmd(const char *path, const cli_vals_t *v, const cli_opt_t *spec, size_t n)
{
    if (drive3_check_options("replay", path, v, spec, n) != 0) return 2;
    char *text = NULL;
    char source[256] = "";
    if (!first_drive3(path, &text, source, sizeof(source))) {
        fprintf(stderr, "lslam replay: %s: no 6-DoF drive settings at its start\n", path);
        return 1;
    }
    replay3_state_t *st = calloc(1, sizeof(*st));
    if (st == NULL) {
        free(text);
        fprintf(stderr, "lslam replay: out of memory\n");
        return 1;
    }
    lslam3_params_t prm;
    float p0[3], R0[9];
    char err[1024];
    char label[600];
    snprintf(label, sizeof(label), "%s: drive_t", path);
    if (params3_parse(label, text, &prm, p0, R0, err, sizeof(err)) != 0) {
        fprintf(stderr, "lslam replay: %s\n", err);
        free(text);
        free(st);
        return 1;
    }
    free(text);
    uint64_t seed = 1;
    drive3_apply_options("replay", v, spec, n, &prm, &seed);
    keep_opts_t keep;
    const int krc = keep_opts_parse("replay", v, spec, n, &keep);
    if (krc != 0) {
        free(st);
        return krc;
    }
    prm.localise = (uint8_t)(prm.localise || keep.localise);
    if (prm.localise && keep.map == NULL && keep.resume == NULL) { /* a checkpoint has its map */
        fprintf(stderr, "lslam replay: %s: its settings say localise = 1: the drive localises on a map: give it with "
                        "--map F\n", path);
        free(st);
        return 2;
    }
    lslam_param_error_t why;
    lslam_map_error_t mwhy = LSLAM_MAP_OK;
    lslam_status_t s0 = lslam3_params_check(&prm, &why);
    if (s0 == LSLAM_OK) s0 = lslam3_init(&st->f, &prm, p0, R0, seed);
    if (s0 == LSLAM_OK && keep.map != NULL && (s0 = lslam3_map_load(&st->f, keep.map, keep.map_len, &mwhy)) != LSLAM_OK) {
        fprintf(stderr, "lslam replay: %s: the filter cannot start on the map: %s\n", path,
                s0 == LSLAM_ERR_NUMERIC ? lslam_map_error_str(mwhy) : lslam_status_str(s0));
        keep_opts_free(&keep);
        free(st);
        return 1;
    }
    if (s0 == LSLAM_OK) s0 = lslam3_runner_init(&st->r, &st->f, 0);
    if (s0 != LSLAM_OK) {
        fprintf(stderr, "lslam replay: %s: the filter refuses its settings: %s\n", path, lslam_status_str(s0));
        keep_opts_free(&keep);
        free(st);
        return 1;
    }
    lslam3_pipeline_init(&st->pl, &st->r);
    const char *traj = cli_get(v, spec, n, "trajectory");
    FILE *tf = traj != NULL ? fopen(traj, "w") : NULL;
    if (traj != NULL && tf == NULL) {
        fprintf(stderr, "lslam replay: cannot write %s: %s\n", traj, strerror(errno));
        keep_opts_free(&keep);
        free(st);
        return 1;
    }
    const char *trace_name = cli_get(v, spec, n, "trace");
    st->trace = trace_name != NULL ? fopen(trace_name, "w") : NULL;
    if (trace_name != NULL && st->trace == NULL) {
        fprintf(stderr, "lslam replay: cannot write %s: %s\n", trace_name, strerror(errno));
        if (tf != NULL) fclose(tf);
        keep_opts_free(&keep);
        free(st);
        return 1;
    }
    if (st->trace != NULL && trace_buf_alloc(&st->tb, prm.n_particles) != 0) {
        fprintf(stderr, "lslam replay: out of memory (the trace)\n");
        fclose(st->trace);
        if (tf != NULL) fclose(tf);
        keep_opts_free(&keep);
        free(st);
        return 1;
    }
    if (st->trace != NULL) eval_trace_header(st->trace);
    printf("6-DoF drive %s (settings: the log's own, drive_t from %s): %s, %u particles, seed %" PRIu64 ", %s "
           "association\n", path, source, lslam_filter_name(prm.kind), (unsigned)prm.n_particles, seed,
           prm.known_association ? "known" : "unknown");
    lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
    struct stat sb;
    int rc = log == NULL || stat(path, &sb) != 0;
    lcm_in_t in = {log, path, rc == 0 ? (long)sb.st_size : 0, 0, 0};
    size_t events = 0, bad = 0, steps = 0;
    uint32_t refused = 0;
    int64_t t_open = INT64_MIN; /* the time whose samples are being fed: written once the next comes */
    rp3_state_t rs;
    memset(&rs, 0, sizeof(rs));
    if (rc == 0 && keep.resume != NULL) {
        if (replay_ckpt_load(keep.resume, keep.resume_len, 3u, &rs, sizeof(rs), &st->f, &st->r, err, sizeof(err)) != 0 ||
            fseek(log->f, (long)rs.lcm_off, SEEK_SET) != 0) {
            fprintf(stderr, "lslam replay: --resume: %s\n", err[0] != '\0' ? err : "the log is shorter than the checkpoint's place in it");
            rc = 1;
        }
        st->pl = rs.pl;
        st->pl.runner = &st->r;
        in.events = (size_t)rs.lcm_events;
        events = (size_t)rs.events;
        bad = (size_t)rs.bad;
        steps = (size_t)rs.steps;
        refused = rs.refused;
        t_open = rs.t_open;
    }
    uint64_t scans_mark = rs.scans;
    lcm_eventlog_event_t *ev;
    int nx = 0;
    while (rc == 0 && (nx = replay_lcm_next(&in, &ev, err, sizeof(err))) == 1) {
        events++;
        lslam_lcm_result_t dr = LSLAM_LCM_OK;
        int64_t t = INT64_MIN;
        int kind = 0;
        if (strcmp(ev->channel, LSLAM_CONTROLS3_CHANNEL) == 0) {
            dr = lslam_lcm_decode_controls3(ev->data, (size_t)ev->datalen, &st->c);
            t = st->c.utime;
            kind = 1;
        } else if (strcmp(ev->channel, LSLAM_FEATURES3D_CHANNEL) == 0) {
            dr = lslam_lcm_decode_features3d(ev->data, (size_t)ev->datalen, &st->fm);
            t = st->fm.utime;
            kind = 2;
        } else if (strcmp(ev->channel, LSLAM_POINTS3D_CHANNEL) == 0) {
            dr = lslam_lcm_decode_points3d(ev->data, (size_t)ev->datalen, &st->pm);
            t = st->pm.utime;
            kind = 3;
        }
        if (kind != 0 && dr != LSLAM_LCM_OK) {
            if (bad++ < 3)
                fprintf(stderr, "lslam replay: %s: event %" PRId64 " on %s: %s (dropped)\n", path, ev->eventnum,
                        ev->channel, lslam_lcm_str(dr));
            kind = 0;
        }
        if (kind != 0) {
            if (t_open != INT64_MIN && t != t_open) { /* every sample of t_open fed: its estimate */
                feed3(st, 1, &refused);
                float p[3], R[9];
                (void)lslam3_estimate(&st->f, p, R);
                if (tf != NULL) drive3_tum(tf, t_open, p, R);
                steps++;
            }
            t_open = t;
            const lslam_status_t ps = kind == 1   ? lslam3_pipeline_controls(&st->pl, &st->c)
                                      : kind == 2 ? lslam3_pipeline_features3d(&st->pl, &st->fm)
                                                  : lslam3_pipeline_points3d(&st->pl, &st->pm);
            (void)ps; /* counted by the pipeline and the runner */
            feed3(st, 0, &refused);
        }
        lcm_eventlog_free_event(ev);
        /* after a whole event, what was then due fed: the place a checkpoint goes on from */
        const uint64_t scans = lslam3_counters(&st->f)->scans;
        if (keep.checkpoint_every != 0u && scans / keep.checkpoint_every != scans_mark / keep.checkpoint_every) {
            scans_mark = scans;
            rs = (rp3_state_t){(int64_t)ftell(log->f), in.events, events, bad, steps, scans, refused, t_open, st->pl};
            rs.pl.runner = NULL;
            if (replay_ckpt_save(keep.checkpoint, 3u, &rs, sizeof(rs), &st->f, &st->r, err, sizeof(err)) != 0) {
                fprintf(stderr, "lslam replay: %s\n", err);
                rc = 1;
                break;
            }
        }
    }
    if (nx < 0) {
        fprintf(stderr, "lslam replay: %s\n", err); /* a cut or damaged log: what came before was replayed */
        rc = 1;
    }
    if (log != NULL) lcm_eventlog_destroy(log);
    if (rc == 0 && t_open != INT64_MIN) {
        feed3(st, 1, &refused);
        float p[3], R[9];
        (void)lslam3_estimate(&st->f, p, R);
        if (tf != NULL) drive3_tum(tf, t_open, p, R);
        steps++;
    }
    if (tf != NULL && fclose(tf) != 0) rc = 1;
    if (st->trace != NULL && fclose(st->trace) != 0) {
        fprintf(stderr, "lslam replay: cannot write %s\n", trace_name);
        rc = 1;
    }
    st->trace = NULL;
    trace_buf_free(&st->tb);
    const lslam3_counters_t *c = lslam3_counters(&st->f);
    const lslam_runner_counters_t *rcn = lslam3_runner_counters(&st->r);
    float p[3], R[9];
    (void)lslam3_estimate(&st->f, p, R);
    const uint16_t best = lslam3_best_particle(&st->f);
    printf("  %zu events, %zu steps: %u controls and %u scans fed; final position %.3f %.3f %.3f; %u landmarks in "
           "the best particle\n", events, steps, rcn->odometry_fed, rcn->scans_fed, (double)p[0], (double)p[1],
           (double)p[2], lslam3_landmark_count(&st->f, best));
    if (prm.localise != 0u) printf("  localising: %u observations no landmark of the map explained (not mapped)\n", c->unmapped);
    if (c->retired != 0u) printf("  retirement: %u landmarks deleted as contradicted\n", c->retired);
    if (prm.band_new_scans != 0u)
        printf("  the band's new landmarks (fresh within %u scans, %g m apart): %u started\n",
               (unsigned)prm.band_new_scans, (double)prm.band_new_sep_m, c->band_started);
    if (prm.promote_hits > 1u)
        printf("  tentative landmarks: %u confirmed, %u deleted unconfirmed (promote %u in %u scans%s)\n", c->promoted,
               c->deleted, (unsigned)prm.promote_hits, (unsigned)prm.promote_scans,
               prm.delete_misses != 0u ? ", or missed in view in a row as often as --delete-misses" : "");
    printf("  dropped: %zu malformed messages, %u bad controls, %u observations beyond a scan's room; the runner: %u "
           "late, %u duplicates, %u refused by the filter\n", bad, st->pl.cnt.bad_controls, st->pl.cnt.obs_dropped,
           rcn->late, rcn->duplicates, refused);
    printf("  numeric faults %u, negative variances repaired %u\n", c->numeric_faults, c->psd_repairs);
    int failed = rc != 0 || bad > 0 || refused > 0 || st->pl.cnt.bad_controls > 0 || rcn->late + rcn->duplicates > 0;
    if (keep.save_map != NULL && map_file_write3(&st->f, best, keep.save_map, err, sizeof(err)) != 0) {
        fprintf(stderr, "lslam replay: --save-map: %s\n", err);
        failed = 1;
    }
    const uint32_t lost = exact_lost(prm.kind, c->pool_full, c->dense_full);
    if (lost > 0u) failed = exact_refuse("replay", 6, path, lost, 1, 1) != 0 || failed;
    keep_opts_free(&keep);
    free(st);
    if (failed && lost == 0u) fprintf(stderr, "lslam replay: %s: input was dropped or refused (above): not the drive as recorded\n", path);
    return failed ? 1 : 0;
}
