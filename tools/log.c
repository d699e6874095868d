#include "textparse.h"
#include "log.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

void log_init(drive_log_t *g)
{
    memset(g, 0, sizeof(*g));
}

void log_free(drive_log_t *g)
{
    free(g->ev);
    free(g->obs);
    free(g->lm);
    free(g->gps);
    free(g->raw);
    memset(g, 0, sizeof(*g));
}

static int grow(void **p, size_t *cap, size_t need, size_t elem)
{
    if (need <= *cap) {
        return 0;
    }
    size_t nc = *cap ? *cap * 2 : 1024;
    while (nc < need) {
        nc *= 2;
    }
    void *q = realloc(*p, nc * elem);
    if (q == NULL) {
        return -1;
    }
    *p = q;
    *cap = nc;
    return 0;
}

static log_event_t *push_event(drive_log_t *g)
{
    if (grow((void **)&g->ev, &g->cap_ev, g->n_ev + 1, sizeof(log_event_t)) != 0) {
        return NULL;
    }
    log_event_t *e = &g->ev[g->n_ev++];
    memset(e, 0, sizeof(*e));
    return e;
}

int log_add_control(drive_log_t *g, int64_t t_us, float v, float s)
{
    log_event_t *e = push_event(g);
    if (e == NULL) {
        return -1;
    }
    e->t_us = t_us;
    e->kind = 'C';
    e->v_mps = v;
    e->u1 = s;
    return 0;
}

int log_add_scan(drive_log_t *g, int64_t t_us, const lslam_obs_t *obs, uint16_t n)
{
    if (grow((void **)&g->obs, &g->cap_obs, g->n_obs + n, sizeof(lslam_obs_t)) != 0) {
        return -1;
    }
    log_event_t *e = push_event(g);
    if (e == NULL) {
        return -1;
    }
    e->t_us = t_us;
    e->kind = 'O';
    e->obs_first = (uint32_t)g->n_obs;
    e->n_obs = n;
    if (n > 0) {
        memcpy(&g->obs[g->n_obs], obs, n * sizeof(*obs));
    }
    g->n_obs += n;
    return 0;
}

int log_set_raw(drive_log_t *g, const uint16_t *raw, uint16_t n_beams)
{
    if (g->n_ev == 0 || g->ev[g->n_ev - 1].kind != 'O' ||
        grow((void **)&g->raw, &g->cap_raw, g->n_raw + n_beams, sizeof(uint16_t)) != 0) {
        return -1;
    }
    log_event_t *e = &g->ev[g->n_ev - 1];
    e->raw_first = (uint32_t)g->n_raw;
    e->n_beams = n_beams;
    memcpy(&g->raw[g->n_raw], raw, n_beams * sizeof(uint16_t));
    g->n_raw += n_beams;
    return 0;
}

int log_add_landmark(drive_log_t *g, double x, double y, uint32_t id)
{
    if (grow((void **)&g->lm, &g->cap_lm, g->n_lm + 1, sizeof(log_landmark_t)) != 0) {
        return -1;
    }
    g->lm[g->n_lm].x = x;
    g->lm[g->n_lm].y = y;
    g->lm[g->n_lm].id = id;
    g->n_lm++;
    return 0;
}

int log_add_fix(drive_log_t *g, int64_t t_us, double x, double y)
{
    if (grow((void **)&g->gps, &g->cap_gps, g->n_gps + 1, sizeof(log_fix_t)) != 0) {
        return -1;
    }
    log_fix_t *f = &g->gps[g->n_gps++];
    f->t_us = t_us;
    f->x = x;
    f->y = y;
    f->valid = 1;
    return 0;
}

void log_set_truth(drive_log_t *g, size_t ev, double x, double y, double phi)
{
    g->ev[ev].has_truth = 1;
    g->ev[ev].tx = x;
    g->ev[ev].ty = y;
    g->ev[ev].tphi = phi;
}

static FILE *open_in(const char *dir, const char *name, const char *mode)
{
    char path[4096];
    snprintf(path, sizeof(path), "%s/%s", dir, name);
    FILE *fp = fopen(path, mode);
    if (fp == NULL && mode[0] == 'w') {
        fprintf(stderr, "lslam: cannot write %s: %s\n", path, strerror(errno));
    }
    return fp;
}

int log_write_dir(const drive_log_t *g, const char *dir)
{
    if (mkdir(dir, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "lslam: cannot create %s: %s\n", dir, strerror(errno));
        return -1;
    }
    FILE *fl = open_in(dir, "log.txt", "w");
    FILE *ft = open_in(dir, "truth.txt", "w");
    FILE *fm = open_in(dir, "landmarks.txt", "w");
    if (fl == NULL || ft == NULL || fm == NULL) {
        if (fl) fclose(fl);
        if (ft) fclose(ft);
        if (fm) fclose(fm);
        return -1;
    }
    const log_meta_t *m = &g->meta;
    const int rate = m->vehicle.motion == LSLAM_MOTION_RATE;
    fprintf(fl, "# lslam-log 2\n");
    fprintf(fl, "# scenario %s\n", m->scenario);
    fprintf(fl, "# seed %" PRIu64 "\n", m->seed);
    if (rate) {
        fprintf(fl, "# robot %.9g %.9g\n", (double)m->vehicle.a_m, (double)m->vehicle.b_m);
    } else {
        fprintf(fl, "# car %.9g %.9g %.9g %.9g\n", (double)m->vehicle.L_m, (double)m->vehicle.H_m, (double)m->vehicle.a_m,
                (double)m->vehicle.b_m);
    }
    fprintf(fl, "# noise %.9g %.9g %.9g %.9g\n", m->sigma_v, m->sigma_steer, m->sigma_range, m->sigma_bearing);
    fprintf(fl, "# sensor %.9g %.9g\n", m->max_range, m->fov);
    fprintf(fl, "# association %.9g %.9g\n", m->gate_chi2, m->new_chi2);
    if (m->retire_misses > 0) {
        fprintf(fl, "# retire %u\n", m->retire_misses);
    }
    if (m->band_new_scans > 0) {
        fprintf(fl, "# band %u %.9g\n", m->band_new_scans, m->band_new_sep_m);
    }
    fprintf(fl, "# start %.17g %.17g %.17g\n", m->start_x, m->start_y, m->start_phi);
    fprintf(ft, "# t_us x_m y_m phi_rad (true pose at every event)\n");
    for (size_t i = 0; i < g->n_ev; i++) {
        const log_event_t *e = &g->ev[i];
        if (e->kind == 'C') {
            fprintf(fl, "%c %" PRId64 " %.9g %.9g\n", rate ? 'R' : 'C', e->t_us, (double)e->v_mps, (double)e->u1);
        } else {
            fprintf(fl, "O %" PRId64 " %u", e->t_us, (unsigned)e->n_obs);
            for (uint16_t k = 0; k < e->n_obs; k++) {
                const lslam_obs_t *o = &g->obs[e->obs_first + k];
                if (o->id == LSLAM_ID_UNKNOWN) {
                    fprintf(fl, " %.9g %.9g -", (double)o->range_m, (double)o->bearing_rad);
                } else {
                    fprintf(fl, " %.9g %.9g %u", (double)o->range_m, (double)o->bearing_rad, (unsigned)o->id);
                }
            }
            fputc('\n', fl);
        }
        if (e->has_truth) {
            fprintf(ft, "%" PRId64 " %.17g %.17g %.17g\n", e->t_us, e->tx, e->ty, e->tphi);
        }
    }
    fprintf(fm, "# id x_m y_m (true landmarks)\n");
    for (size_t i = 0; i < g->n_lm; i++) {
        fprintf(fm, "%u %.17g %.17g\n", (unsigned)g->lm[i].id, g->lm[i].x, g->lm[i].y);
    }
    const int bad = ferror(fl) || ferror(ft) || ferror(fm);
    fclose(fl);
    fclose(ft);
    fclose(fm);
    if (bad) {
        fprintf(stderr, "lslam: write error in %s\n", dir);
        return -1;
    }
    return 0;
}

/* ---- reading ---------------------------------------------------------------------------- */


/* what the reader has seen of the vehicle: its header and the odometry records' kind */
typedef struct {
    int version;
    int vehicle;  /* 0 none, 'c' "# car", 'r' "# robot" */
    int odometry; /* 0 none yet, 'C' or 'R' */
} rd_vehicle_t;

/* the header lines: every number finite (as the core's float), nothing after the last one */
static int parse_header(drive_log_t *g, const char *s, tp_ctx_t *c, rd_vehicle_t *vh)
{
    log_meta_t *m = &g->meta;
    char key[32];
    int used = 0;
    if (sscanf(s, "# %31s%n", key, &used) != 1) {
        return 0; /* a plain comment */
    }
    s += used;
    double v[4];
    if (strcmp(key, "scenario") == 0) {
        int n2 = 0;
        if (sscanf(s, " %63s%n", m->scenario, &n2) != 1 || !tp_end(s + n2))
            return tp_fail(c, "scenario needs a name (one word)");
    } else if (strcmp(key, "seed") == 0) {
        uint64_t sd;
        if (tp_u64(&s, &sd) != 0 || !tp_end(s)) return tp_fail(c, "seed needs a whole number >= 0");
        m->seed = sd;
    } else if (strcmp(key, "car") == 0) {
        if (tp_f64s(&s, v, 4) != 0 || !tp_end(s)) return tp_fail(c, "car needs L H a b");
        if (vh->vehicle != 0) return tp_fail(c, "a log has one vehicle line");
        vh->vehicle = 'c';
        m->vehicle.L_m = (float)v[0];
        m->vehicle.H_m = (float)v[1];
        m->vehicle.a_m = (float)v[2];
        m->vehicle.b_m = (float)v[3];
        m->vehicle.motion = LSLAM_MOTION_CAR;
    } else if (strcmp(key, "robot") == 0) {
        if (vh->version < 2) return tp_fail(c, "'# robot' (the rate model) needs '# lslam-log 2'");
        if (tp_f64s(&s, v, 2) != 0 || !tp_end(s))
            return tp_fail(c, "robot needs a b (the sensor from the centre of rotation)");
        if (vh->vehicle != 0) return tp_fail(c, "a log has one vehicle line");
        if (vh->odometry == 'C') return tp_fail(c, "'# robot' after car odometry (C) records");
        vh->vehicle = 'r';
        m->vehicle = lslam_vehicle_rate((float)v[0], (float)v[1]);
    } else if (strcmp(key, "noise") == 0) {
        if (tp_f64s(&s, v, 4) != 0 || !tp_end(s) || !(v[0] >= 0 && v[1] >= 0 && v[2] >= 0 && v[3] >= 0))
            return tp_fail(c, "noise needs sigma_v sigma_steer sigma_range sigma_bearing, each >= 0");
        m->sigma_v = v[0];
        m->sigma_steer = v[1];
        m->sigma_range = v[2];
        m->sigma_bearing = v[3];
    } else if (strcmp(key, "sensor") == 0) {
        if (tp_f64s(&s, v, 2) != 0 || !tp_end(s) || !(v[0] > 0 && v[1] > 0))
            return tp_fail(c, "sensor needs max_range fov, each > 0");
        m->max_range = v[0];
        m->fov = v[1];
    } else if (strcmp(key, "association") == 0) {
        if (tp_f64s(&s, v, 2) != 0 || !tp_end(s) || !(v[0] > 0 && v[1] > 0))
            return tp_fail(c, "association needs gate new (chi-square thresholds), each > 0");
        m->gate_chi2 = v[0];
        m->new_chi2 = v[1];
    } else if (strcmp(key, "retire") == 0) {
        if (tp_f64s(&s, v, 1) != 0 || !tp_end(s) || !(v[0] >= 1 && v[0] <= 255 && v[0] == floor(v[0])))
            return tp_fail(c, "retire needs the contradictions that delete a confirmed landmark, a whole number in [1, 255]");
        m->retire_misses = (unsigned)v[0];
    } else if (strcmp(key, "band") == 0) {
        if (tp_f64s(&s, v, 2) != 0 || !tp_end(s) || !(v[0] >= 1 && v[0] <= 255 && v[0] == floor(v[0])) ||
            !(v[1] >= 0 && v[1] <= 1000))
            return tp_fail(c, "band needs the scans within which a landmark is fresh, a whole number in [1, 255], "
                              "and the least distance in metres, in [0, 1000]");
        m->band_new_scans = (unsigned)v[0];
        m->band_new_sep_m = v[1];
    } else if (strcmp(key, "start") == 0) {
        if (tp_f64s(&s, v, 3) != 0 || !tp_end(s)) return tp_fail(c, "start needs x y phi");
        m->start_x = v[0];
        m->start_y = v[1];
        m->start_phi = v[2];
    }
    return 0;
}

/* the optional truth.txt (t_us x y phi, times not decreasing: every event at a time gets its
 * pose) and landmarks.txt (id x y); '#' lines are comments. Each reads one line: 0, or -1 with
 * the refusal in c */
typedef struct {
    drive_log_t *g;
    size_t ev;
    int64_t last_t;
    unsigned beyond_line; /* truth.txt's first line after the log's last record (0: none) */
} side_t;

static int truth_line(side_t *d, const char *s, tp_ctx_t *c)
{
    int64_t t;
    double v[3];
    if (tp_i64(&s, &t) != 0 || tp_f64s(&s, v, 3) != 0 || !tp_end(s)) {
        return tp_fail(c, "expected 't_us x y phi' (finite numbers)");
    }
    if (t < d->last_t) {
        return tp_fail(c, "time goes backwards");
    }
    d->last_t = t;
    drive_log_t *g = d->g;
    if (d->beyond_line == 0 && (g->n_ev == 0 || t > g->ev[g->n_ev - 1].t_us)) {
        d->beyond_line = (unsigned)c->line;
    }
    while (d->ev < g->n_ev && g->ev[d->ev].t_us < t) {
        d->ev++;
    }
    for (size_t j = d->ev; j < g->n_ev && g->ev[j].t_us == t; j++) {
        log_set_truth(g, j, v[0], v[1], v[2]);
    }
    return 0;
}

static int landmark_line(side_t *d, const char *s, tp_ctx_t *c)
{
    int64_t id;
    double v[2];
    if (tp_i64(&s, &id) != 0 || id < 0 || id >= (int64_t)LSLAM_ID_UNKNOWN || tp_f64s(&s, v, 2) != 0 || !tp_end(s)) {
        return tp_fail(c, "expected 'id x y' (an id >= 0, finite numbers)");
    }
    return log_add_landmark(d->g, v[0], v[1], (uint32_t)id) != 0 ? tp_fail(c, "out of memory") : 0;
}

/* dir/name line by line through fn; 0 also when the file is absent; *beyond (may be NULL): the
 * first line of a time after the log's last record */
static int read_side(drive_log_t *g, const char *dir, const char *name, int (*fn)(side_t *, const char *, tp_ctx_t *),
                     unsigned *beyond, char *err, size_t errlen)
{
    char file[4200];
    snprintf(file, sizeof(file), "%s/%s", dir, name);
    FILE *fp = fopen(file, "r");
    if (fp == NULL) {
        return 0;
    }
    tp_ctx_t c = {file, 0, err, errlen};
    side_t d = {g, 0, INT64_MIN, 0};
    char *line = NULL;
    size_t cap = 0;
    int rc = 0;
    while (rc == 0 && getline(&line, &cap, fp) >= 0) {
        c.line++;
        if (line[0] != '#' && !tp_end(line)) {
            rc = fn(&d, line, &c);
        }
    }
    free(line);
    fclose(fp);
    if (beyond != NULL) *beyond = d.beyond_line;
    return rc;
}

int log_read_dir(drive_log_t *g, const char *path, char *err, size_t errlen)
{
    char dir[4096];
    char file[4200];
    struct stat stt;
    log_init(g);
    if (stat(path, &stt) == 0 && S_ISDIR(stt.st_mode)) {
        snprintf(dir, sizeof(dir), "%s", path);
    } else {
        snprintf(dir, sizeof(dir), "%s", path);
        char *slash = strrchr(dir, '/');
        if (slash != NULL) {
            *slash = '\0';
        } else {
            snprintf(dir, sizeof(dir), ".");
        }
    }
    if (stat(path, &stt) == 0 && S_ISDIR(stt.st_mode)) {
        snprintf(file, sizeof(file), "%s/log.txt", dir);
    } else {
        snprintf(file, sizeof(file), "%s", path);
    }
    FILE *fp = fopen(file, "r");
    if (fp == NULL) {
        snprintf(err, errlen, "%s: %s", file, strerror(errno));
        return -1;
    }
    tp_ctx_t c = {file, 0, err, errlen};
    char *line = NULL;
    size_t cap = 0;
    ssize_t len;
    int rc = 0;
    int64_t last_t = INT64_MIN;
    int seen_magic = 0;
    rd_vehicle_t vh = {0, 0, 0};
    lslam_obs_t buf[LSLAM_MAX_OBS];
    while (rc == 0 && (len = getline(&line, &cap, fp)) >= 0) {
        c.line++;
        const char *s = line;
        if (tp_end(s)) {
            continue;
        }
        if (s[0] == '#') {
            if (strncmp(s, "# lslam-log ", 12) == 0) {
                seen_magic = 1;
                const char *q = s + 12;
                int64_t ver = 0;
                vh.version = tp_i64(&q, &ver) == 0 && tp_end(q) && (ver == 1 || ver == 2) ? (int)ver : 0;
                if (vh.version != 1 && vh.version != 2) {
                    rc = tp_fail(&c, "unsupported log version (this reader knows versions 1 and 2)");
                }
                continue;
            }
            rc = parse_header(g, s, &c, &vh);
            continue;
        }
        if (!seen_magic) {
            rc = tp_fail(&c, "not an lslam log: the first line must be '# lslam-log 2' (or 1)");
            break;
        }
        const char kind = s[0];
        s++;
        int64_t t;
        if (tp_i64(&s, &t) != 0) {
            rc = tp_fail(&c, "expected a time stamp in integer microseconds");
            break;
        }
        if (t < last_t) {
            rc = tp_fail(&c, "time goes backwards");
            break;
        }
        last_t = t;
        if (kind == 'C' || kind == 'R') {
            double v;
            double st;
            if (kind == 'R' && vh.version < 2) {
                rc = tp_fail(&c, "a rate odometry line (R) needs '# lslam-log 2'");
                break;
            }
            if (kind == 'R' ? vh.vehicle != 'r' : vh.vehicle == 'r') {
                rc = tp_fail(&c, kind == 'R' ? "a rate odometry line (R) needs the '# robot a b' header"
                                          : "a car odometry line (C) in a log of a '# robot' (use R t_us v_mps omega_rps)");
                break;
            }
            vh.odometry = kind;
            if (tp_f64(&s, &v) != 0 || tp_f64(&s, &st) != 0 || !tp_end(s)) {
                rc = tp_fail(&c, kind == 'R' ? "a rate odometry line is 'R t_us v_mps omega_rps' with finite values"
                                          : "a control line is 'C t_us v_mps steer_rad' with finite values");
                break;
            }
            if (log_add_control(g, t, (float)v, (float)st) != 0) {
                rc = tp_fail(&c, "out of memory");
            }
        } else if (kind == 'O') {
            int64_t n;
            if (tp_i64(&s, &n) != 0 || n < 0 || n > LSLAM_MAX_OBS) {
                rc = tp_fail(&c, "an observation line is 'O t_us n (range bearing id){n}' with n <= LSLAM_MAX_OBS");
                break;
            }
            for (int64_t k = 0; k < n && rc == 0; k++) {
                double r;
                double b;
                if (tp_f64(&s, &r) != 0 || tp_f64(&s, &b) != 0) {
                    rc = tp_fail(&c, "observation: expected finite range and bearing");
                    break;
                }
                while (*s == ' ' || *s == '\t') {
                    s++;
                }
                uint32_t id = LSLAM_ID_UNKNOWN;
                if (*s == '-') {
                    s++;
                } else {
                    int64_t iv;
                    if (tp_i64(&s, &iv) != 0 || iv < 0 || iv >= (int64_t)LSLAM_ID_UNKNOWN) {
                        rc = tp_fail(&c, "observation: expected a landmark id or '-'");
                        break;
                    }
                    id = (uint32_t)iv;
                }
                if (!(r > 0.0)) {
                    rc = tp_fail(&c, "observation: range must be > 0");
                    break;
                }
                buf[k].range_m = (float)r;
                buf[k].bearing_rad = (float)b;
                buf[k].id = id;
            }
            if (rc == 0 && !tp_end(s)) {
                rc = tp_fail(&c, "observation line: more values than its count says");
            }
            if (rc == 0 && log_add_scan(g, t, buf, (uint16_t)n) != 0) {
                rc = tp_fail(&c, "out of memory");
            }
        } else {
            rc = tp_fail(&c, "unknown line type (expected C, R, O or #)");
        }
    }
    free(line);
    fclose(fp);
    if (rc == 0 && !seen_magic) {
        snprintf(err, errlen, "%s: empty or not an lslam log", file);
        rc = -1;
    }
    size_t scans = 0;
    for (size_t i = 0; i < g->n_ev; i++) scans += g->ev[i].kind == 'O';
    if (rc == 0 && (scans == 0 || scans == g->n_ev)) {
        snprintf(err, errlen, "%s: %s: no drive to run", file,
                 g->n_ev == 0 ? "a header and no record" : scans == 0 ? "no scan (O record)" : "no odometry (C record)");
        rc = -1;
    }
    if (rc != 0) {
        log_free(g);
        return rc;
    }
    /* optional ground truth and map */
    unsigned beyond = 0;
    rc = read_side(g, dir, "truth.txt", truth_line, &beyond, err, errlen);
    if (rc == 0 && beyond != 0) {
        snprintf(err, errlen, "%s: cut short of its truth: its last record is at %" PRId64 " us, truth.txt goes on "
                 "from line %u", file, g->ev[g->n_ev - 1].t_us, beyond);
        rc = -1;
    }
    if (rc == 0) {
        rc = read_side(g, dir, "landmarks.txt", landmark_line, NULL, err, errlen);
    }
    if (rc != 0) {
        log_free(g);
    }
    return rc;
}
