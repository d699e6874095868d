#include "dataset.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "align.h"
#include "conf.h"
#include "geom.h"
#include "lslam/detect.h"

#define MAXNUM 400

int dataset_is(const char *name)
{
    return name != NULL && (strcmp(name, "victoria-park") == 0 || strcmp(name, "car-park") == 0);
}

/* ---- a numeric text file, one record per line --------------------------------------------- */
typedef struct {
    FILE *fp;
    char path[4096];
    size_t line;
    char *buf;
    size_t cap;
} numfile_t;

static int nf_open(numfile_t *f, const char *root, const char *rel, char *err, size_t errlen)
{
    memset(f, 0, sizeof(*f));
    if (root == NULL || rel[0] == '/') { /* a path of its own (--laser FILE) */
        snprintf(f->path, sizeof(f->path), "%s", rel);
    } else {
        snprintf(f->path, sizeof(f->path), "%s/%s", root, rel);
    }
    f->fp = fopen(f->path, "r");
    if (f->fp == NULL) {
        struct stat sb;
        const int have_root = root != NULL && stat(root, &sb) == 0 && S_ISDIR(sb.st_mode);
        /* where the file comes from, for the files of a layout the script writes */
        const char *from = strstr(rel, "aa3_lsr2_scan_times") ? " (the scan times: scripts/datasets.py victoria-park "
                                                                 "writes them from ACFR's aa3_lsr2.mat)"
                           : strstr(rel, "text_from_mat/") ? " (scripts/datasets.py victoria-park writes it from ACFR's "
                                                              "aa3_dr.mat / aa3_gpsx.mat)"
                           : strstr(rel, "car_park/text/") ? " (scripts/datasets.py car-park writes it from "
                                                             "data_set.mat)"
                           : strstr(rel, "utias_aer1513/text/") ? " (scripts/datasets.py starry-night writes it from "
                                                                  "dataset3.mat)"
                                                                : "";
        if (root != NULL && rel[0] != '/' && !have_root) {
            snprintf(err, errlen, "cannot read %s: the data root %s is not a folder (give --data DIR or LSLAM_DATA; "
                     "docs/datasets.md)", f->path, root);
        } else {
            snprintf(err, errlen, "cannot read %s: %s%s (docs/datasets.md lays out a data root)", f->path,
                     strerror(errno), from);
        }
        return -1;
    }
    return 0;
}

static void nf_close(numfile_t *f)
{
    if (f->fp) fclose(f->fp);
    free(f->buf);
    memset(f, 0, sizeof(*f));
}

/* next record: between nmin and nmax finite numbers; 1 = got one, 0 = end of file, -1 = error */
static int nf_next(numfile_t *f, double *v, int nmin, int nmax, int *got, char *err, size_t errlen)
{
    for (;;) {
        const ssize_t len = getline(&f->buf, &f->cap, f->fp);
        if (len < 0) {
            if (ferror(f->fp)) {
                snprintf(err, errlen, "%s:%zu: read error", f->path, f->line + 1);
                return -1;
            }
            return 0;
        }
        f->line++;
        char *p = f->buf;
        while (*p == ' ' || *p == '\t') p++;
        if (*p == '\0' || *p == '\n' || *p == '\r' || *p == '#') {
            continue; /* blank or comment line */
        }
        if (f->buf[len - 1] != '\n' && !feof(f->fp)) {
            snprintf(err, errlen, "%s:%zu: line not terminated", f->path, f->line);
            return -1;
        }
        int n = 0;
        for (;;) {
            while (*p == ' ' || *p == '\t' || *p == ',') p++;
            if (*p == '\0' || *p == '\n' || *p == '\r') break;
            if (n >= nmax) {
                snprintf(err, errlen, "%s:%zu: more than %d numbers", f->path, f->line, nmax);
                return -1;
            }
            char *end;
            errno = 0;
            const double d = strtod(p, &end);
            if (end == p || errno == ERANGE || !isfinite(d)) {
                snprintf(err, errlen, "%s:%zu: field %d is not a finite number", f->path, f->line, n + 1);
                return -1;
            }
            v[n++] = d;
            p = end;
            if (*p != '\0' && *p != ' ' && *p != '\t' && *p != ',' && *p != '\n' && *p != '\r') {
                snprintf(err, errlen, "%s:%zu: field %d is not a number", f->path, f->line, n);
                return -1;
            }
        }
        if (n < nmin) {
            snprintf(err, errlen, "%s:%zu: %d numbers, expected %d%s (truncated line?)", f->path, f->line, n, nmin,
                     nmax > nmin ? " or more" : "");
            return -1;
        }
        *got = n;
        return 1;
    }
}

static int bad(numfile_t *f, char *err, size_t errlen, const char *what)
{
    snprintf(err, errlen, "%s:%zu: %s", f->path, f->line, what);
    return -1;
}

/* ---- growing arrays of the reader ------------------------------------------------------- */
typedef struct {
    int64_t t_us;
    float v, s;
} ctl_t;

typedef struct {
    int64_t t_us;
    uint32_t first;
    uint16_t n;
    uint8_t raw; /* features from the raw laser */
    uint32_t raw_first; /* its words, at acc_t.rw[raw_first], 361 of them */
} rscan_t;

typedef struct {
    ctl_t *c;
    size_t nc, capc;
    rscan_t *s;
    size_t ns, caps;
    lslam_obs_t *o;
    size_t no, capo;
    uint16_t *rw; /* the raw words of the scans with raw laser */
    size_t nrw, caprw;
    size_t dropped; /* observations beyond LSLAM_MAX_OBS in one scan (counted, reported) */
} acc_t;

static int grow(void **p, size_t *cap, size_t need, size_t elem)
{
    if (need <= *cap) return 0;
    size_t nc = *cap ? *cap * 2 : 1024;
    while (nc < need) nc *= 2;
    void *q = realloc(*p, nc * elem);
    if (q == NULL) return -1;
    *p = q;
    *cap = nc;
    return 0;
}

static void acc_free(acc_t *a)
{
    free(a->c);
    free(a->s);
    free(a->o);
    free(a->rw);
    memset(a, 0, sizeof(*a));
}

static int acc_ctl(acc_t *a, int64_t t, double v, double s)
{
    if (grow((void **)&a->c, &a->capc, a->nc + 1, sizeof(ctl_t))) return -1;
    a->c[a->nc++] = (ctl_t){t, (float)v, (float)s};
    return 0;
}

/* a scan at t; raw (361 words) or NULL: its features come from the reference detections */
static int acc_scan(acc_t *a, int64_t t, const uint16_t *raw)
{
    if (grow((void **)&a->s, &a->caps, a->ns + 1, sizeof(rscan_t))) return -1;
    if (raw != NULL) {
        if (grow((void **)&a->rw, &a->caprw, a->nrw + 361, sizeof(uint16_t))) return -1;
        memcpy(&a->rw[a->nrw], raw, 361 * sizeof(uint16_t));
    }
    a->s[a->ns++] = (rscan_t){t, (uint32_t)a->no, 0, raw != NULL, (uint32_t)a->nrw};
    if (raw != NULL) a->nrw += 361;
    return 0;
}

/* add an observation to the last scan (range, vehicle-frame bearing) */
static int acc_obs(acc_t *a, double r, double b)
{
    if (a->ns == 0 || grow((void **)&a->o, &a->capo, a->no + 1, sizeof(lslam_obs_t))) return -1;
    if (a->s[a->ns - 1].n >= LSLAM_MAX_OBS) { /* the core takes at most LSLAM_MAX_OBS per scan */
        a->dropped++;
        return 0;
    }
    a->o[a->no++] = (lslam_obs_t){(float)r, (float)b, LSLAM_ID_UNKNOWN};
    a->s[a->ns - 1].n++;
    return 0;
}

static int64_t ms_to_us(double ms)
{
    return (int64_t)llround(ms * 1000.0);
}

static int64_t s_to_us(double s)
{
    return (int64_t)llround(s * 1e6);
}

/* controls and scans merged by time into g (a scan before a control of the same time stamp);
 * counts the scans and features kept by their source */
static int merge(const acc_t *a, drive_log_t *g, int64_t t_end, dataset_info_t *info)
{
    info->scans_raw = info->scans_reference = info->features_raw = info->features_reference = 0;
    info->features_dropped = a->dropped;
    size_t i = 0, j = 0;
    while (i < a->nc || j < a->ns) {
        const int take_scan = j < a->ns && (i >= a->nc || a->s[j].t_us <= a->c[i].t_us);
        const int64_t t = take_scan ? a->s[j].t_us : a->c[i].t_us;
        if (t > t_end) break;
        if (take_scan) {
            if (log_add_scan(g, t, &a->o[a->s[j].first], a->s[j].n) != 0) return -1;
            if (a->s[j].raw && log_set_raw(g, &a->rw[a->s[j].raw_first], 361) != 0) return -1;
            if (a->s[j].raw) {
                info->scans_raw++;
                info->features_raw += a->s[j].n;
            } else {
                info->scans_reference++;
                info->features_reference += a->s[j].n;
            }
            j++;
        } else {
            if (log_add_control(g, t, a->c[i].v, a->c[i].s) != 0) return -1;
            i++;
        }
    }
    return 0;
}

/* ---- GPS: outliers and the start pose ----------------------------------------------------- */
/* least-squares quadratic through the neighbours lo..hi of fix i (not i itself; with a previous
 * fit c, only those within gate of it); c = {x0, x1, x2, y0, y1, y2} in t - t_i [s]. 0 = ok */
static int quad_fit(const log_fix_t *fix, size_t lo, size_t hi, size_t i, const double *prev, double gate, double *c)
{
    double A[3][3] = {{0}}, bx[3] = {0}, by[3] = {0};
    size_t m = 0;
    for (size_t k = lo; k <= hi; k++) {
        if (k == i) continue;
        const double t = (double)(fix[k].t_us - fix[i].t_us) * 1e-6;
        if (prev != NULL &&
            hypot(fix[k].x - (prev[0] + t * (prev[1] + t * prev[2])), fix[k].y - (prev[3] + t * (prev[4] + t * prev[5]))) >
                gate)
            continue;
        const double p[3] = {1.0, t, t * t};
        for (int r = 0; r < 3; r++) {
            for (int q = 0; q < 3; q++) A[r][q] += p[r] * p[q];
            bx[r] += p[r] * fix[k].x;
            by[r] += p[r] * fix[k].y;
        }
        m++;
    }
    if (m < 5) return -1;
    /* Cramer's rule on the 3x3 normal equations */
    const double det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) - A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                       A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
    if (!(fabs(det) > 1e-12)) return -1;
    for (int d = 0; d < 2; d++) {
        const double *b = d ? by : bx;
        for (int col = 0; col < 3; col++) {
            double M[3][3];
            memcpy(M, A, sizeof(M));
            for (int r = 0; r < 3; r++) M[r][col] = b[r];
            c[3 * d + col] = (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
                              M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                              M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])) / det;
        }
    }
    return 0;
}

size_t dataset_gps_outliers(log_fix_t *fix, size_t n, double half_window_s, double gate_m)
{
    size_t dropped = 0;
    const int64_t hw = (int64_t)llround(half_window_s * 1e6);
    uint8_t *keep = malloc(n + 1);
    if (keep == NULL) return 0;
    size_t lo = 0;
    for (size_t i = 0; i < n; i++) {
        while (fix[lo].t_us < fix[i].t_us - hw) lo++;
        size_t hi = i;
        while (hi + 1 < n && fix[hi + 1].t_us <= fix[i].t_us + hw) hi++;
        /* a robust local quadratic: fit, drop the neighbours farther than gate_m, fit again */
        double c0[6], c1[6];
        const int ok = quad_fit(fix, lo, hi, i, NULL, 0.0, c0) == 0 && quad_fit(fix, lo, hi, i, c0, gate_m, c1) == 0;
        /* a fix without enough neighbours to judge it is kept */
        keep[i] = !(ok && hypot(fix[i].x - c1[0], fix[i].y - c1[3]) > gate_m);
    }
    for (size_t i = 0; i < n; i++) {
        dropped += fix[i].valid && !keep[i];
        fix[i].valid = fix[i].valid && keep[i];
    }
    free(keep);
    return dropped;
}

/* fixes outside the run's time span (before the first or after the last event) are not used */
static size_t gps_outside_run(drive_log_t *g)
{
    size_t n = 0;
    if (g->n_ev == 0) return 0;
    for (size_t i = 0; i < g->n_gps; i++) {
        if (g->gps[i].t_us < g->ev[0].t_us || g->gps[i].t_us > g->ev[g->n_ev - 1].t_us) {
            n += g->gps[i].valid;
            g->gps[i].valid = 0;
        }
    }
    return n;
}

void dataset_dead_reckoning(const drive_log_t *g, const double pose0[3], const int64_t *times, size_t n,
                            double (*out)[3])
{
    double p[3] = {pose0[0], pose0[1], pose0[2]};
    double v = 0, s = 0;
    int64_t t = g->n_ev ? g->ev[0].t_us : 0;
    const lslam_vehicle_t *c = &g->meta.vehicle;
    size_t k = 0;
    size_t i = 0;
    for (;;) {
        const int64_t t_next_ev = i < g->n_ev ? g->ev[i].t_us : INT64_MAX;
        const int64_t t_next_out = k < n ? times[k] : INT64_MAX;
        if (t_next_ev == INT64_MAX && t_next_out == INT64_MAX) break;
        const int64_t tn = t_next_ev < t_next_out ? t_next_ev : t_next_out;
        if (tn > t) {
            const double dt = (double)(tn - t) * 1e-6;
            geom_dr_step(c, p, v, s, dt);
            t = tn;
        }
        if (t_next_out <= t_next_ev) {
            out[k][0] = p[0];
            out[k][1] = p[1];
            out[k][2] = p[2];
            k++;
        } else {
            if (g->ev[i].kind == 'C') {
                v = g->ev[i].v_mps;
                s = g->ev[i].u1;
            }
            i++;
        }
    }
}

size_t dataset_gps_dr_check(drive_log_t *g, double half_window_s, double gate_m)
{
    const size_t n = g->n_gps;
    int64_t *tt = calloc(n + 1, sizeof(int64_t));
    double (*dr)[3] = calloc(n + 1, sizeof(*dr));
    double *src = calloc(2 * (n + 1), sizeof(double));
    double *dst = calloc(2 * (n + 1), sizeof(double));
    uint8_t *keep = calloc(n + 1, 1);
    size_t dropped = 0;
    if (!tt || !dr || !src || !dst || !keep || n == 0) goto out;
    for (size_t i = 0; i < n; i++) tt[i] = g->gps[i].t_us;
    const double z[3] = {0, 0, 0};
    dataset_dead_reckoning(g, z, tt, n, dr);
    const int64_t hw = (int64_t)llround(half_window_s * 1e6);
    size_t lo = 0;
    for (size_t i = 0; i < n; i++) {
        keep[i] = g->gps[i].valid;
        if (!g->gps[i].valid) continue;
        while (g->gps[lo].t_us < g->gps[i].t_us - hw) lo++;
        size_t hi = i;
        while (hi + 1 < n && g->gps[hi + 1].t_us <= g->gps[i].t_us + hw) hi++;
        /* the dead-reckoned path of the window, rigidly fitted to its other valid fixes, twice:
         * the second time without the fixes farther than gate_m from the first fit */
        double R[4], t[2];
        int ok = 0;
        for (int pass = 0; pass < 2; pass++) {
            size_t m = 0;
            for (size_t k = lo; k <= hi; k++) {
                if (k == i || !g->gps[k].valid) continue;
                if (pass == 1) {
                    const double x = R[0] * dr[k][0] + R[1] * dr[k][1] + t[0];
                    const double y = R[2] * dr[k][0] + R[3] * dr[k][1] + t[1];
                    if (hypot(x - g->gps[k].x, y - g->gps[k].y) > gate_m) continue;
                }
                src[2 * m] = dr[k][0];
                src[2 * m + 1] = dr[k][1];
                dst[2 * m] = g->gps[k].x;
                dst[2 * m + 1] = g->gps[k].y;
                m++;
            }
            /* the car must move across the window for the fit to fix the rotation */
            const double span = m ? hypot(src[2 * (m - 1)] - src[0], src[2 * (m - 1) + 1] - src[1]) : 0.0;
            ok = m >= 5 && span > 2.0 * gate_m && align_rigid_2d(src, dst, m, R, t) == 0;
            if (!ok) break;
        }
        if (!ok) continue; /* not enough to judge: kept */
        const double x = R[0] * dr[i][0] + R[1] * dr[i][1] + t[0];
        const double y = R[2] * dr[i][0] + R[3] * dr[i][1] + t[1];
        keep[i] = hypot(x - g->gps[i].x, y - g->gps[i].y) <= gate_m;
    }
    for (size_t i = 0; i < n; i++) {
        dropped += g->gps[i].valid && !keep[i];
        g->gps[i].valid = keep[i];
    }
out:
    free(tt);
    free(dr);
    free(src);
    free(dst);
    free(keep);
    return dropped;
}

/* start pose: dead reckoning from the origin, rigidly fitted (Eigen::umeyama) to the valid GPS
 * fixes of the first fit_m metres travelled (docs/datasets.md: not the GPS chord) */
static int fit_start(drive_log_t *g, double fit_m, dataset_info_t *info, char *err, size_t errlen)
{
    const int64_t t0 = g->ev[0].t_us;
    size_t n = 0;
    int64_t *tt = calloc(g->n_gps + 1, sizeof(int64_t));
    double (*dr)[3] = malloc((g->n_gps + 1) * sizeof(*dr));
    double *src = malloc((g->n_gps + 1) * 2 * sizeof(double));
    double *dst = malloc((g->n_gps + 1) * 2 * sizeof(double));
    if (!tt || !dr || !src || !dst) {
        free(tt), free(dr), free(src), free(dst);
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    for (size_t i = 0; i < g->n_gps; i++) {
        if (g->gps[i].valid && g->gps[i].t_us >= t0) tt[n++] = g->gps[i].t_us;
    }
    const double z[3] = {0, 0, 0};
    dataset_dead_reckoning(g, z, tt, n, dr);
    size_t m = 0;
    double travelled = 0;
    for (size_t i = 0, k = 0; i < g->n_gps && k < n; i++) {
        if (!(g->gps[i].valid && g->gps[i].t_us >= t0)) continue;
        if (k > 0) travelled += hypot(dr[k][0] - dr[k - 1][0], dr[k][1] - dr[k - 1][1]);
        if (travelled > fit_m) break;
        src[2 * m] = dr[k][0];
        src[2 * m + 1] = dr[k][1];
        dst[2 * m] = g->gps[i].x;
        dst[2 * m + 1] = g->gps[i].y;
        m++;
        k++;
    }
    double R[4], t[2];
    /* the fit needs the car to have moved: at least 3 fixes spanning a few metres */
    const double span = m ? hypot(src[2 * (m - 1)] - src[0], src[2 * (m - 1) + 1] - src[1]) : 0.0;
    if (m < 3 || span < 0.5 * fit_m || align_rigid_2d(src, dst, m, R, t) != 0) {
        free(tt), free(dr), free(src), free(dst);
        snprintf(err, errlen, "cannot fit the start pose: %zu GPS fixes over the first %.0f m", m, fit_m);
        return -1;
    }
    double ss = 0;
    for (size_t i = 0; i < m; i++) {
        const double x = R[0] * src[2 * i] + R[1] * src[2 * i + 1] + t[0] - dst[2 * i];
        const double y = R[2] * src[2 * i] + R[3] * src[2 * i + 1] + t[1] - dst[2 * i + 1];
        ss += x * x + y * y;
    }
    g->meta.start_x = t[0];
    g->meta.start_y = t[1];
    g->meta.start_phi = atan2(R[2], R[0]);
    info->start_fit_m = sqrt(ss / (double)m);
    info->start_fit_fixes = m;
    free(tt), free(dr), free(src), free(dst);
    return 0;
}

/* a file of "time a b" records in non-decreasing time; each goes to fn (0 = taken, else the
 * error it names) */
typedef const char *(*record_fn)(void *ctx, int64_t t_us, double a, double b);

static int read_timed_pairs(const char *root, const char *rel, double time_scale_us, record_fn fn, void *ctx,
                            size_t *n_read, char *err, size_t errlen)
{
    numfile_t f;
    if (nf_open(&f, root, rel, err, errlen)) return -1;
    double v[3];
    int got, rc;
    int64_t last = INT64_MIN;
    *n_read = 0;
    while ((rc = nf_next(&f, v, 3, 3, &got, err, errlen)) == 1) {
        const int64_t t = (int64_t)llround(v[0] * time_scale_us);
        if (t < last) {
            rc = bad(&f, err, errlen, "time goes backwards");
            break;
        }
        last = t;
        const char *why = fn(ctx, t, v[1], v[2]);
        if (why != NULL) {
            rc = bad(&f, err, errlen, why);
            break;
        }
        (*n_read)++;
    }
    if (rc == 0 && *n_read == 0) {
        snprintf(err, errlen, "%s: no records", f.path);
        rc = -1;
    }
    nf_close(&f);
    return rc < 0 ? -1 : 0;
}

static const char *take_fix(void *ctx, int64_t t, double x, double y)
{
    return log_add_fix((drive_log_t *)ctx, t, x, y) != 0 ? "out of memory" : NULL;
}

static const char *take_control(void *ctx, int64_t t, double v, double s)
{
    if (fabs(v) > 50.0 || fabs(s) > 1.2) {
        return "speed or steering out of range (|v| <= 50 m/s, |steer| <= 1.2 rad)";
    }
    return acc_ctl((acc_t *)ctx, t, v, s) != 0 ? "out of memory" : NULL;
}

/* the GPS rules (docs/datasets.md), then the start pose fitted over the first fit_m metres */
static int gps_and_start(drive_log_t *g, double fit_m, dataset_info_t *info, char *err, size_t errlen)
{
    info->gps_outside = gps_outside_run(g);
    info->gps_dropped = dataset_gps_outliers(g->gps, g->n_gps, 5.0, 2.0);
    info->gps_dropped += dataset_gps_dr_check(g, 10.0, 2.0);
    return fit_start(g, fit_m, info, err, errlen);
}

static int read_gps(drive_log_t *g, const char *root, const char *rel, double time_scale_us, char *err, size_t errlen)
{
    size_t n;
    return read_timed_pairs(root, rel, time_scale_us, take_fix, g, &n, err, errlen);
}

static int read_controls(acc_t *a, const char *root, const char *rel, double time_scale_us, char *err, size_t errlen)
{
    size_t n;
    return read_timed_pairs(root, rel, time_scale_us, take_control, a, &n, err, errlen);
}

/* raw scans "idx t_ms raw1..raw361" (the Victoria Park first-2000 export) through the core
 * tree detector; scans[idx-1] must exist; raw_of[idx-1] = 1 for scans done here */
static int vp_raw(acc_t *a, const char *root, const char *rel, const int64_t *stimes, size_t n_scan,
                  uint8_t *raw_of, dataset_info_t *info, char *err, size_t errlen)
{
    numfile_t f;
    if (nf_open(&f, root, rel, err, errlen)) return -1;
    static double v[MAXNUM];
    uint16_t raw[361];
    static lslam_detect_scratch_t ws;
    lslam_feature_t feat[LSLAM_MAX_OBS];
    const lslam_scan_format_t fmt = lslam_scan_format_acfr();
    lslam_tree_params_t tp;
    lslam_tree_params_default(&tp);
    int got, rc;
    while ((rc = nf_next(&f, v, 363, 363, &got, err, errlen)) == 1) {
        const double idx = v[0];
        if (idx < 1 || idx > (double)n_scan || idx != floor(idx)) {
            rc = bad(&f, err, errlen, "scan index outside the scan-time list");
            break;
        }
        const size_t k = (size_t)idx - 1;
        if (llabs(ms_to_us(v[1]) - stimes[k]) > 1000) {
            rc = bad(&f, err, errlen, "scan time differs from the scan-time list");
            break;
        }
        int okv = 1;
        for (int b = 0; b < 361; b++) {
            if (v[2 + b] < 0 || v[2 + b] > 65535 || v[2 + b] != floor(v[2 + b])) okv = 0;
            raw[b] = (uint16_t)v[2 + b];
        }
        if (!okv) {
            rc = bad(&f, err, errlen, "a beam is not a 16-bit unsigned integer");
            break;
        }
        uint16_t nf = 0;
        lslam_detect_report_t rep;
        if (lslam_detect_trees(&fmt, &tp, raw, 361, &ws, feat, LSLAM_MAX_OBS, &nf, &rep) != LSLAM_OK) {
            rc = bad(&f, err, errlen, "detector refused the scan");
            break;
        }
        raw_of[k] = 1;
        a->dropped += rep.dropped;
        /* stored per scan index; placed in time order below */
        if (acc_scan(a, stimes[k], raw) != 0) {
            rc = bad(&f, err, errlen, "out of memory");
            break;
        }
        for (uint16_t q = 0; q < nf; q++) {
            if (acc_obs(a, feat[q].range_m, feat[q].bearing_rad) != 0) {
                rc = bad(&f, err, errlen, "out of memory");
                break;
            }
        }
        info->features_raw += nf;
        info->scans_raw++;
    }
    nf_close(&f);
    return rc < 0 ? -1 : 0;
}

/* steering calibration of the logged controls: s = scale * s_logged + offset */
static void calibrate_steering(acc_t *a, double scale, double offset)
{
    for (size_t i = 0; i < a->nc; i++) {
        a->c[i].s = (float)(scale * (double)a->c[i].s + offset);
    }
}

static int cmp_scan(const void *pa, const void *pb)
{
    const rscan_t *x = pa, *y = pb;
    return (x->t_us > y->t_us) - (x->t_us < y->t_us);
}

#define VP_RAW_ALL "victoria_park/text_from_mat/aa3_lsr2_raw.txt"
#define VP_RAW_2000 "victoria_park/zaragoza_first2000_scans/sick_first2000_raw_uint16.txt"
#define VP_REFERENCE "victoria_park/derived_detections/zt_detections.txt"

/* root/rel exists (a file, or a symlink to one) */
static int exists(const char *root, const char *rel)
{
    char p[PATH_MAX];
    snprintf(p, sizeof(p), "%s/%s", root, rel);
    return access(p, R_OK) == 0;
}

static int load_victoria(const dataset_opts_t *o, const char *root, drive_log_t *g, dataset_info_t *info, char *err,
                         size_t errlen)
{
    acc_t a;
    memset(&a, 0, sizeof(a));
    int rc = -1;
    int64_t *stimes = NULL;
    uint8_t *raw_of = NULL;
    size_t n_scan = 0, cap_scan = 0;
    numfile_t f;
    memset(&f, 0, sizeof(f));
    if (read_controls(&a, root, "victoria_park/text_from_mat/aa3_dr.txt", 1000.0, err, errlen)) goto out;
    if (o->steer_cal == 2) {
        calibrate_steering(&a, o->steer_scale, o->steer_offset_rad);
    }
    /* scan times */
    if (nf_open(&f, root, "victoria_park/text_from_mat/aa3_lsr2_scan_times.txt", err, errlen)) goto out;
    double v[MAXNUM];
    int got, r;
    while ((r = nf_next(&f, v, 2, 2, &got, err, errlen)) == 1) {
        if (v[0] != (double)(n_scan + 1)) {
            bad(&f, err, errlen, "scan indices must be 1, 2, 3, ...");
            goto out;
        }
        const int64_t t = ms_to_us(v[1]);
        if (n_scan > 0 && t < stimes[n_scan - 1]) {
            bad(&f, err, errlen, "time goes backwards");
            goto out;
        }
        if (grow((void **)&stimes, &cap_scan, n_scan + 1, sizeof(int64_t))) goto out;
        stimes[n_scan++] = t;
    }
    nf_close(&f);
    if (r < 0) goto out;
    raw_of = calloc(n_scan + 1, 1);
    if (raw_of == NULL) goto out;
    if (o->source != DETECT_REFERENCE) {
        /* the raw laser: --laser FILE, else the whole run's (scripts/datasets.py from aa3_lsr2.mat),
         * else the first 2000 scans' export; with none, auto takes the reference detections */
        const char *rel = o->laser ? o->laser : VP_RAW_ALL;
        if (o->laser == NULL && !exists(root, rel)) rel = VP_RAW_2000;
        if (o->laser != NULL || exists(root, rel) || o->source == DETECT_RAW) {
            if (vp_raw(&a, o->laser ? NULL : root, rel, stimes, n_scan, raw_of, info, err, errlen)) goto out;
        }
    }
    size_t without_raw = 0;
    for (size_t k = 0; k < n_scan; k++) without_raw += !raw_of[k];
    /* the reference detections: only for scans that have no raw laser (a root laid out from the
     * whole raw laser needs none) */
    if (o->source != DETECT_RAW && (without_raw > 0 || o->source == DETECT_REFERENCE)) {
        if (!exists(root, VP_REFERENCE)) {
            snprintf(err, errlen, "%s of the %zu scans have no raw laser here: they need the reference detections "
                     "%s/%s (or the whole raw laser, %s/%s: scripts/datasets.py; docs/datasets.md)", without_raw == n_scan
                     ? "all" : "some", n_scan, root, VP_REFERENCE, root, VP_RAW_ALL);
            goto out;
        }
        /* reference detections for the scans without raw laser: "idx t_ms range bearing diameter" */
        if (nf_open(&f, root, VP_REFERENCE, err, errlen)) goto out;
        size_t next = 0; /* scans before this index have been added */
        while ((r = nf_next(&f, v, 5, 5, &got, err, errlen)) == 1) {
            if (v[0] < 1 || v[0] > (double)n_scan || v[0] != floor(v[0])) {
                bad(&f, err, errlen, "scan index outside the scan-time list");
                goto out;
            }
            const size_t k = (size_t)v[0] - 1;
            if (k + 1 < next) {
                bad(&f, err, errlen, "scan indices go backwards");
                goto out;
            }
            if (!(v[2] > 0) || v[3] < -0.01 || v[3] > M_PI + 0.01) {
                bad(&f, err, errlen, "range must be > 0 and bearing in [0, pi]");
                goto out;
            }
            while (next <= k) { /* every scan gets an entry, also those without trees */
                if (!raw_of[next]) {
                    if (acc_scan(&a, stimes[next], NULL)) goto out;
                    info->scans_reference++;
                }
                next++;
            }
            if (!raw_of[k]) {
                if (acc_obs(&a, v[2], v[3] - M_PI / 2)) goto out;
                info->features_reference++;
            }
        }
        nf_close(&f);
        if (r < 0) goto out;
        for (; next < n_scan; next++) {
            if (!raw_of[next]) {
                if (acc_scan(&a, stimes[next], NULL)) goto out;
                info->scans_reference++;
            }
        }
    }
    qsort(a.s, a.ns, sizeof(rscan_t), cmp_scan);
    log_init(g);
    const int64_t t0 = a.nc && a.ns ? (a.c[0].t_us < a.s[0].t_us ? a.c[0].t_us : a.s[0].t_us) : 0;
    const int64_t t_end = o->duration_s > 0 ? t0 + s_to_us(o->duration_s) : INT64_MAX;
    if (merge(&a, g, t_end, info)) goto out;
    if (read_gps(g, root, "victoria_park/text_from_mat/aa3_gpsx.txt", 1000.0, err, errlen)) goto out;
    /* meta: the vehicle, noise and association of data/victoria-park.conf */
    snprintf(g->meta.scenario, sizeof(g->meta.scenario), "victoria-park");
    double fit_m;
    if (conf_dataset("victoria-park", &g->meta, &fit_m, err, errlen)) goto out;
    if (o->max_range_m > 0) g->meta.max_range = o->max_range_m;
    if (gps_and_start(g, fit_m, info, err, errlen)) goto out;
    rc = 0;
out:
    if (rc != 0 && err[0] == '\0') snprintf(err, errlen, "victoria-park: out of memory");
    nf_close(&f);
    free(stimes);
    free(raw_of);
    acc_free(&a);
    return rc;
}

static int load_carpark(const dataset_opts_t *o, const char *root, drive_log_t *g, dataset_info_t *info, char *err,
                        size_t errlen)
{
    acc_t a;
    memset(&a, 0, sizeof(a));
    int rc = -1;
    numfile_t fr, fi;
    memset(&fr, 0, sizeof(fr));
    memset(&fi, 0, sizeof(fi));
    static double vr[MAXNUM], vi[MAXNUM];
    if (read_controls(&a, root, "car_park/text/carpark_dr.txt", 1e6, err, errlen)) goto out;
    if (o->steer_cal == 2) {
        calibrate_steering(&a, o->steer_scale, o->steer_offset_rad);
    }
    if (nf_open(&fr, root, "car_park/text/carpark_laser_range_m.txt", err, errlen) ||
        nf_open(&fi, root, "car_park/text/carpark_laser_intensity.txt", err, errlen))
        goto out;
    const lslam_scan_format_t fmt = lslam_scan_format_acfr();
    lslam_reflector_params_t rp;
    lslam_reflector_params_default(&rp);
    int got, r1, r2;
    int64_t last = INT64_MIN;
    for (;;) {
        r1 = nf_next(&fr, vr, 362, 362, &got, err, errlen);
        if (r1 < 0) goto out;
        r2 = nf_next(&fi, vi, 362, 362, &got, err, errlen);
        if (r2 < 0) goto out;
        if (r1 == 0 && r2 == 0) break;
        if (r1 != r2 || vr[0] != vi[0]) {
            snprintf(err, errlen, "%s:%zu: range and intensity files disagree (line count or time)", fi.path, fi.line);
            goto out;
        }
        const int64_t t = s_to_us(vr[0]);
        if (t < last) {
            bad(&fr, err, errlen, "time goes backwards");
            goto out;
        }
        last = t;
        uint16_t raw[361];
        for (int b = 0; b < 361; b++) {
            const double cm = floor(vr[1 + b] * 100.0 + 0.5);
            const double lev = vi[1 + b] / 8192.0;
            if (cm < 0 || cm > 8191) { /* the file the bad value is in */
                bad(&fr, err, errlen, "beam range must be in [0, 81.91] m");
                goto out;
            }
            if (lev < 0 || lev > 7 || lev != floor(lev)) {
                bad(&fi, err, errlen, "intensity must be a multiple of 8192 below 65536");
                goto out;
            }
            raw[b] = (uint16_t)((unsigned)cm | ((unsigned)lev << 13));
        }
        lslam_feature_t feat[LSLAM_MAX_OBS];
        uint16_t nf = 0;
        lslam_detect_report_t rep;
        if (lslam_detect_reflectors(&fmt, &rp, raw, 361, feat, LSLAM_MAX_OBS, &nf, &rep) != LSLAM_OK ||
            acc_scan(&a, t, raw) != 0)
            goto out;
        a.dropped += rep.dropped;
        for (uint16_t q = 0; q < nf; q++) {
            if (acc_obs(&a, feat[q].range_m, feat[q].bearing_rad)) goto out;
        }
        info->scans_raw++;
        info->features_raw += nf;
    }
    log_init(g);
    const int64_t t0 = a.c[0].t_us < (a.ns ? a.s[0].t_us : INT64_MAX) ? a.c[0].t_us : a.s[0].t_us;
    const int64_t t_end = o->duration_s > 0 ? t0 + s_to_us(o->duration_s) : INT64_MAX;
    if (merge(&a, g, t_end, info)) goto out;
    if (read_gps(g, root, "car_park/text/carpark_gps.txt", 1e6, err, errlen)) goto out;
    /* surveyed beacons (kinematic GPS, 2 cm): the map's ground truth, optional (without them no
     * map error is measured) */
    if (exists(root, "car_park/text/carpark_beacons.txt")) {
        numfile_t fb;
        if (nf_open(&fb, root, "car_park/text/carpark_beacons.txt", err, errlen)) goto out;
        double vb[2];
        int rb;
        uint32_t id = 0;
        while ((rb = nf_next(&fb, vb, 2, 2, &got, err, errlen)) == 1) {
            if (log_add_landmark(g, vb[0], vb[1], id++)) {
                rb = bad(&fb, err, errlen, "out of memory");
                break;
            }
        }
        nf_close(&fb);
        if (rb < 0) goto out;
    }
    snprintf(g->meta.scenario, sizeof(g->meta.scenario), "car-park");
    double fit_m;
    if (conf_dataset("car-park", &g->meta, &fit_m, err, errlen)) goto out;
    if (o->max_range_m > 0) g->meta.max_range = o->max_range_m;
    if (gps_and_start(g, fit_m, info, err, errlen)) goto out;
    rc = 0;
out:
    if (rc != 0 && err[0] == '\0') snprintf(err, errlen, "car-park: out of memory");
    nf_close(&fr);
    nf_close(&fi);
    acc_free(&a);
    return rc;
}

int dataset_load(const char *name, const dataset_opts_t *o, drive_log_t *g, dataset_info_t *info, char *err,
                 size_t errlen)
{
    dataset_opts_t d;
    memset(&d, 0, sizeof(d));
    if (o == NULL) o = &d;
    memset(info, 0, sizeof(*info));
    log_init(g);
    err[0] = '\0';
    const char *root = o->root ? o->root : conf_data_root();
    int rc;
    if (name != NULL && strcmp(name, "victoria-park") == 0) {
        rc = load_victoria(o, root, g, info, err, errlen);
    } else if (name != NULL && strcmp(name, "car-park") == 0) {
        rc = load_carpark(o, root, g, info, err, errlen);
    } else {
        snprintf(err, errlen, "unknown dataset '%s' (victoria-park, car-park)", name ? name : "");
        return -1;
    }
    if (rc != 0) {
        log_free(g);
        return -1;
    }
    for (size_t i = 0; i < g->n_ev; i++) {
        if (g->ev[i].kind == 'C') info->controls++;
        else info->scans++;
    }
    info->gps_fixes = g->n_gps;
    info->duration_s = g->n_ev ? (double)(g->ev[g->n_ev - 1].t_us - g->ev[0].t_us) * 1e-6 : 0.0;
    return 0;
}

/* ---- the tree detector against the reference detections ------------------------------------ */
int dataset_detector_check(const char *root, size_t max_scans, double tol_range_m, double tol_bearing_rad,
                           detector_check_t *c, FILE *extras, char *err, size_t errlen)
{
    memset(c, 0, sizeof(*c));
    err[0] = '\0';
    if (root == NULL) root = conf_data_root();
    numfile_t fr, fd;
    if (nf_open(&fr, root, "victoria_park/zaragoza_first2000_scans/sick_first2000_raw_uint16.txt", err, errlen))
        return -1;
    if (nf_open(&fd, root, "victoria_park/derived_detections/zt_detections.txt", err, errlen)) {
        nf_close(&fr);
        return -1;
    }
    static double v[MAXNUM];
    static lslam_detect_scratch_t ws;
    double d[5];
    int have_d = 0;
    int got, rc = 0;
    const lslam_scan_format_t fmt = lslam_scan_format_acfr();
    lslam_tree_params_t tp;
    lslam_tree_params_default(&tp);
    while (c->scans < max_scans && (rc = nf_next(&fr, v, 363, 363, &got, err, errlen)) == 1) {
        uint16_t raw[361];
        for (int b = 0; b < 361; b++) {
            if (v[2 + b] < 0 || v[2 + b] > 65535) {
                rc = bad(&fr, err, errlen, "a beam is not a 16-bit unsigned integer");
                goto out;
            }
            raw[b] = (uint16_t)v[2 + b];
        }
        lslam_feature_t feat[LSLAM_MAX_OBS];
        uint8_t used[LSLAM_MAX_OBS] = {0};
        uint16_t nf = 0;
        if (lslam_detect_trees(&fmt, &tp, raw, 361, &ws, feat, LSLAM_MAX_OBS, &nf, NULL) != LSLAM_OK) {
            rc = bad(&fr, err, errlen, "detector refused the scan");
            goto out;
        }
        /* the reference trees of this scan */
        for (;;) {
            if (!have_d) {
                const int r = nf_next(&fd, d, 5, 5, &got, err, errlen);
                if (r < 0) {
                    rc = -1;
                    goto out;
                }
                if (r == 0) break;
                have_d = 1;
            }
            if (d[0] < v[0]) { /* a scan without raw laser in between: skip */
                have_d = 0;
                continue;
            }
            if (d[0] > v[0]) break;
            have_d = 0;
            c->reference++;
            const double rb = d[3] - M_PI / 2;
            int hit = -1;
            double best = INFINITY;
            for (uint16_t q = 0; q < nf; q++) {
                const double dr = fabs(feat[q].range_m - d[2]);
                const double db = fabs(feat[q].bearing_rad - rb);
                if (used[q] || dr > tol_range_m || db > tol_bearing_rad) continue;
                if (dr + db < best) {
                    best = dr + db;
                    hit = q;
                }
            }
            if (hit >= 0) {
                used[hit] = 1;
                c->found++;
                const double dd = fabs(feat[hit].size_m - d[4]);
                c->max_range_diff = fmax(c->max_range_diff, fabs(feat[hit].range_m - d[2]));
                c->max_bearing_diff = fmax(c->max_bearing_diff, fabs(feat[hit].bearing_rad - rb));
                c->max_size_diff = fmax(c->max_size_diff, dd);
            }
        }
        if (extras != NULL) {
            for (uint16_t q = 0; q < nf; q++) {
                if (!used[q])
                    fprintf(extras, "extra: scan %.0f range %.3f m bearing %.2f deg diameter %.3f m\n", v[0],
                            (double)feat[q].range_m, (double)feat[q].bearing_rad * 180.0 / M_PI, (double)feat[q].size_m);
            }
        }
        c->detected += nf;
        c->scans++;
    }
    if (rc >= 0) rc = 0;
    c->extra = c->detected - c->found;
out:
    nf_close(&fr);
    nf_close(&fd);
    return rc < 0 ? -1 : 0;
}
