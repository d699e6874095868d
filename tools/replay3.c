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
#include "lcm/lcm_msgs.h"
#include "lslam/runner3.h"
#include "lslam_msg_controls3_t.h"
#include "lslam_msg_drive_t.h"
#include "lslam_msg_features3d_t.h"
#include "lslam_msg_points3d_t.h"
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
    static const char *const planar_only[] = {"gate", "new", "ess", "ci-split", "slip",
                                              "weigh-ignored", "promote", "delete-misses", "cond",
                                              "smooth", "batch-noise", "landmarks", "heading-oracle",
                                              "smoothed-trajectory", "batch-trajectory", "detections", "laser",
                                              "duration", "max-range", "steer-cal", "noise-v", "noise-steer-deg",
                                              "noise-range", "noise-bearing-deg", "config", "start", "can",
                                              "lidar-channel", "features-channel", "realtime"};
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

/* ---- the drive's settings as text (drive_t.config): every parameter, exactly --------------- */

typedef struct {
    const char *name;
    char type; /* f float, h uint16, w uint32, b uint8, k the filter's kind */
    size_t off;
} p3_field_t;

#define P3F(nm, t, member) {nm, t, offsetof(lslam3_params_t, member)}
static const p3_field_t k_fields[] = {
    P3F("n_particles", 'h', n_particles), P3F("kind", 'k', kind), P3F("motion", 'w', motion),
    P3F("sigma_v_x", 'f', sigma_v_mps[0]), P3F("sigma_v_y", 'f', sigma_v_mps[1]), P3F("sigma_v_z", 'f', sigma_v_mps[2]),
    P3F("sigma_w_x", 'f', sigma_w_rps[0]), P3F("sigma_w_y", 'f', sigma_w_rps[1]), P3F("sigma_w_z", 'f', sigma_w_rps[2]),
    P3F("sigma_range", 'f', sigma_range_m), P3F("sigma_az", 'f', sigma_az_rad), P3F("sigma_el", 'f', sigma_el_rad),
    P3F("known_association", 'b', known_association), P3F("gate_chi2", 'f', gate_chi2), P3F("new_chi2", 'f', new_chi2),
    P3F("resample_ess_frac", 'f', resample_ess_frac), P3F("max_speed", 'f', max_speed_mps),
    P3F("max_rate", 'f', max_rate_rps), P3F("max_obs_range", 'f', max_obs_range_m),
    P3F("min_obs_range", 'f', min_obs_range_m), P3F("min_point_sigma", 'f', min_point_sigma_m),
    P3F("max_gap_ms", 'w', max_gap_ms), P3F("max_updates", 'h', max_updates), P3F("active_slots", 'h', active_slots),
    P3F("active_window", 'h', active_window), P3F("ci_w_min", 'f', ci_w_min), P3F("ci_w_max", 'f', ci_w_max),
    P3F("ci_split", 'b', ci_split), P3F("rotation_proposal", 'b', rotation_proposal),
    P3F("sampled_association", 'b', sampled_association),
};
#define N_FIELDS (sizeof(k_fields) / sizeof(k_fields[0]))

static void put(char *buf, size_t cap, size_t *len, const char *fmt, ...) __attribute__((format(printf, 4, 5)));
static void put(char *buf, size_t cap, size_t *len, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    const int k = vsnprintf(buf + *len, *len < cap ? cap - *len : 0, fmt, ap);
    va_end(ap);
    if (k > 0) *len += (size_t)k;
}

static size_t params3_text(const lslam3_params_t *prm, const float p0[3], const float R0[9], char *buf, size_t cap)
{
    size_t len = 0;
    put(buf, cap, &len, "dof 6\n");
    for (size_t i = 0; i < N_FIELDS; i++) {
        const char *at = (const char *)prm + k_fields[i].off;
        switch (k_fields[i].type) {
        case 'f': {
            float x;
            memcpy(&x, at, sizeof(x));
            put(buf, cap, &len, "%s %.9g\n", k_fields[i].name, (double)x);
            break;
        }
        case 'h': {
            uint16_t x;
            memcpy(&x, at, sizeof(x));
            put(buf, cap, &len, "%s %u\n", k_fields[i].name, (unsigned)x);
            break;
        }
        case 'w': {
            uint32_t x;
            memcpy(&x, at, sizeof(x));
            put(buf, cap, &len, "%s %" PRIu32 "\n", k_fields[i].name, x);
            break;
        }
        case 'b': {
            uint8_t x;
            memcpy(&x, at, sizeof(x));
            put(buf, cap, &len, "%s %u\n", k_fields[i].name, (unsigned)x);
            break;
        }
        default: {
            lslam_filter_kind_t x;
            memcpy(&x, at, sizeof(x));
            put(buf, cap, &len, "%s %s\n", k_fields[i].name, lslam_filter_name(x));
            break;
        }
        }
    }
    put(buf, cap, &len, "start_p %.9g %.9g %.9g\n", (double)p0[0], (double)p0[1], (double)p0[2]);
    put(buf, cap, &len, "start_R");
    for (int i = 0; i < 9; i++) put(buf, cap, &len, " %.9g", (double)R0[i]);
    put(buf, cap, &len, "\n");
    return len;
}

/* the settings back: every field and the start, each once; -1 with err naming the line */
static int params3_parse(const char *label, const char *text, lslam3_params_t *prm, float p0[3], float R0[9], char *err,
                         size_t errlen)
{
    lslam3_params_default(prm);
    unsigned char seen[N_FIELDS + 2];
    memset(seen, 0, sizeof(seen));
    const char *s = text;
    size_t line = 0;
    while (*s != '\0') {
        line++;
        const char *e = strchr(s, '\n');
        const size_t len = e != NULL ? (size_t)(e - s) : strlen(s);
        char ln[512];
        if (len >= sizeof(ln)) {
            snprintf(err, errlen, "%s: line %zu: too long", label, line);
            return -1;
        }
        memcpy(ln, s, len);
        ln[len] = '\0';
        s = e != NULL ? e + 1 : s + len;
        char key[64];
        int used = 0;
        if (sscanf(ln, "%63s %n", key, &used) != 1) continue; /* a blank line */
        const char *val = ln + used;
        char *end = NULL;
        int ok = 0;
        size_t idx = N_FIELDS + 2;
        if (strcmp(key, "dof") == 0) {
            ok = strcmp(val, "6") == 0;
            idx = N_FIELDS + 2;
        } else if (strcmp(key, "start_p") == 0 || strcmp(key, "start_R") == 0) {
            const int np = key[6] == 'p' ? 3 : 9;
            float *out = np == 3 ? p0 : R0;
            const char *q = val;
            ok = 1;
            for (int i = 0; i < np && ok; i++) {
                errno = 0;
                out[i] = strtof(q, &end);
                ok = end != q && errno == 0 && isfinite(out[i]);
                q = end;
            }
            while (ok && *q == ' ') q++;
            ok = ok && *q == '\0';
            idx = np == 3 ? N_FIELDS : N_FIELDS + 1;
        } else {
            for (size_t i = 0; i < N_FIELDS; i++) {
                if (strcmp(key, k_fields[i].name) != 0) continue;
                idx = i;
                char *at = (char *)prm + k_fields[i].off;
                errno = 0;
                if (k_fields[i].type == 'f') {
                    const float x = strtof(val, &end);
                    ok = end != val && *end == '\0' && errno == 0 && isfinite(x);
                    memcpy(at, &x, sizeof(x));
                } else if (k_fields[i].type == 'k') {
                    lslam_filter_kind_t x;
                    ok = lslam_filter_parse(val, &x) == LSLAM_OK;
                    memcpy(at, &x, sizeof(x));
                } else {
                    const unsigned long x = strtoul(val, &end, 10);
                    const unsigned long hi = k_fields[i].type == 'b' ? 255ul : k_fields[i].type == 'h' ? 65535ul : 4294967295ul;
                    ok = end != val && *end == '\0' && errno == 0 && x <= hi && val[0] != '-';
                    if (k_fields[i].type == 'b') {
                        const uint8_t y = (uint8_t)x;
                        memcpy(at, &y, sizeof(y));
                    } else if (k_fields[i].type == 'h') {
                        const uint16_t y = (uint16_t)x;
                        memcpy(at, &y, sizeof(y));
                    } else {
                        const uint32_t y = (uint32_t)x;
                        memcpy(at, &y, sizeof(y));
                    }
                }
                break;
            }
            if (idx == N_FIELDS + 2) {
                snprintf(err, errlen, "%s: line %zu: unknown setting '%s'", label, line, key);
                return -1;
            }
        }
        if (!ok) {
            snprintf(err, errlen, "%s: line %zu: bad value for '%s': '%s'", label, line, key, val);
            return -1;
        }
        if (idx < N_FIELDS + 2) {
            if (seen[idx]) {
                snprintf(err, errlen, "%s: line %zu: '%s' given twice", label, line, key);
                return -1;
            }
            seen[idx] = 1;
        }
    }
    for (size_t i = 0; i < N_FIELDS + 2; i++) {
        if (!seen[i]) {
            snprintf(err, errlen, "%s: the setting '%s' is missing", label,
                     i < N_FIELDS ? k_fields[i].name : i == N_FIELDS ? "start_p" : "start_R");
            return -1;
        }
    }
    return 0;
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
        }
    }
    return 0;
}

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
    lslam_param_error_t why;
    lslam_status_t s0 = lslam3_params_check(&prm, &why);
    if (s0 == LSLAM_OK) s0 = lslam3_init(&st->f, &prm, p0, R0, seed);
    if (s0 == LSLAM_OK) s0 = lslam3_runner_init(&st->r, &st->f, 0);
    if (s0 != LSLAM_OK) {
        fprintf(stderr, "lslam replay: %s: the filter refuses its settings: %s\n", path, lslam_status_str(s0));
        free(st);
        return 1;
    }
    lslam3_pipeline_init(&st->pl, &st->r);
    const char *traj = cli_get(v, spec, n, "trajectory");
    FILE *tf = traj != NULL ? fopen(traj, "w") : NULL;
    if (traj != NULL && tf == NULL) {
        fprintf(stderr, "lslam replay: cannot write %s: %s\n", traj, strerror(errno));
        free(st);
        return 1;
    }
    printf("6-DoF drive %s (settings: the log's own, drive_t from %s): %s, %u particles, seed %" PRIu64 ", %s "
           "association\n", path, source, lslam_filter_name(prm.kind), (unsigned)prm.n_particles, seed,
           prm.known_association ? "known" : "unknown");
    lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
    struct stat sb;
    int rc = log == NULL || stat(path, &sb) != 0;
    lcm_in_t in = {log, path, rc == 0 ? (long)sb.st_size : 0, 0};
    size_t events = 0, bad = 0, steps = 0;
    uint32_t refused = 0;
    int64_t t_open = INT64_MIN; /* the time whose samples are being fed: written once the next comes */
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
    const lslam3_counters_t *c = lslam3_counters(&st->f);
    const lslam_runner_counters_t *rcn = lslam3_runner_counters(&st->r);
    float p[3], R[9];
    (void)lslam3_estimate(&st->f, p, R);
    printf("  %zu events, %zu steps: %u controls and %u scans fed; final position %.3f %.3f %.3f; %u landmarks in "
           "the first particle\n", events, steps, rcn->odometry_fed, rcn->scans_fed, (double)p[0], (double)p[1],
           (double)p[2], lslam3_landmark_count(&st->f, 0));
    printf("  dropped: %zu malformed messages, %u bad controls, %u observations beyond a scan's room; the runner: %u "
           "late, %u duplicates, %u refused by the filter\n", bad, st->pl.cnt.bad_controls, st->pl.cnt.obs_dropped,
           rcn->late, rcn->duplicates, refused);
    printf("  numeric faults %u, negative variances repaired %u\n", c->numeric_faults, c->psd_repairs);
    const int failed = rc != 0 || bad > 0 || refused > 0 || st->pl.cnt.bad_controls > 0 || rcn->late + rcn->duplicates > 0;
    free(st);
    if (failed) fprintf(stderr, "lslam replay: %s: input was dropped or refused (above): not the drive as recorded\n", path);
    return failed ? 1 : 0;
}
