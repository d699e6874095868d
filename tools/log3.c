/* The 6-DoF log format (log3.h, docs/log-format.md). */
#include "log3.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "textparse.h"

#define LOG3_MAGIC "# lslam-log3 1"

static void log_path(const char *path, char *out, size_t n)
{
    struct stat st;
    if (stat(path, &st) == 0 && S_ISDIR(st.st_mode)) {
        snprintf(out, n, "%s/log.txt", path);
    } else {
        snprintf(out, n, "%s", path);
    }
}

int log3_is(const char *path)
{
    char p[4200];
    log_path(path, p, sizeof(p));
    FILE *fp = fopen(p, "r");
    if (fp == NULL) return 0;
    char line[64] = "";
    const int ok = fgets(line, sizeof(line), fp) != NULL && strncmp(line, LOG3_MAGIC, strlen(LOG3_MAGIC)) == 0 &&
                   tp_end(line + strlen(LOG3_MAGIC));
    fclose(fp);
    return ok;
}

void log3_params(const drive3_t *d, const log3_meta_t *m, lslam3_params_t *prm)
{
    lslam3_params_default(prm);
    prm->motion = d->motion;
    for (int i = 0; i < 3; i++) {
        prm->sigma_v_mps[i] = m->sigma_v[i];
        prm->sigma_w_rps[i] = m->sigma_w[i];
    }
    prm->sigma_range_m = m->sigma_range;
    prm->sigma_az_rad = m->sigma_az;
    prm->sigma_el_rad = m->sigma_el;
    prm->max_obs_range_m = 2.0f * m->max_range;
    if (m->view_az > 0.0f && m->view_el > 0.0f) { /* the view known: its range the sensor's */
        prm->view_range_m = m->max_range;
        prm->view_az_rad = m->view_az;
        prm->view_el_rad = m->view_el;
        prm->view_yaw_rad = m->view_yaw;
        prm->view_pitch_rad = m->view_pitch;
    }
}

/* ---- writing ------------------------------------------------------------------------------- */
static void put_id(FILE *fp, uint32_t id)
{
    if (id == LSLAM_ID_UNKNOWN) {
        fprintf(fp, " -");
    } else {
        fprintf(fp, " %u", (unsigned)id);
    }
}

int log3_write_dir(const drive3_t *d, const log3_meta_t *m, const char *dir)
{
    if (mkdir(dir, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "lslam: cannot create %s: %s\n", dir, strerror(errno));
        return -1;
    }
    char p[4200];
    snprintf(p, sizeof(p), "%s/log.txt", dir);
    FILE *fp = fopen(p, "w");
    if (fp == NULL) {
        fprintf(stderr, "lslam: cannot write %s: %s\n", p, strerror(errno));
        return -1;
    }
    const int airplane = d->motion == LSLAM3_MOTION_AIRPLANE;
    fprintf(fp, LOG3_MAGIC "\n# scenario %s\n# seed %llu\n# vehicle %s\n# sensor %s %.9g\n", m->scenario,
            (unsigned long long)m->seed, airplane ? "airplane" : "rigid", d->pts != NULL ? "points" : "spherical",
            (double)m->max_range);
    fprintf(fp, "# noise %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n", (double)m->sigma_v[0], (double)m->sigma_v[1],
            (double)m->sigma_v[2], (double)m->sigma_w[0], (double)m->sigma_w[1], (double)m->sigma_w[2],
            (double)m->sigma_range, (double)m->sigma_az, (double)m->sigma_el);
    if (m->view_az > 0.0f && m->view_el > 0.0f) {
        fprintf(fp, "# view %.9g %.9g", (double)m->view_az * 180.0 / M_PI, (double)m->view_el * 180.0 / M_PI);
        if (m->view_yaw != 0.0f || m->view_pitch != 0.0f) /* the direction when not body X */
            fprintf(fp, " %.9g %.9g", (double)m->view_yaw * 180.0 / M_PI, (double)m->view_pitch * 180.0 / M_PI);
        fputc('\n', fp);
    }
    if (m->impairments[0] != '\0') fprintf(fp, "# impairments %s\n", m->impairments);
    const double *sp = d->has_truth ? d->p[0] : d->start_p;
    const double *sR = d->has_truth ? d->R[0] : d->start_R;
    fprintf(fp, "# start %.17g %.17g %.17g", sp[0], sp[1], sp[2]);
    for (int i = 0; i < 9; i++) fprintf(fp, " %.17g", sR[i]);
    fprintf(fp, "\n");
    if (d->loop_step != DRIVE3_NO_LOOP) fprintf(fp, "# loop %lld\n", (long long)d->t_us[d->loop_step]);
    const int nu = airplane ? 3 : 6;
    for (size_t k = 0; k < d->n; k++) {
        fprintf(fp, "U %lld", (long long)d->t_us[k]);
        for (int i = 0; i < nu; i++) fprintf(fp, " %.9g", (double)d->u[k][i]);
        fprintf(fp, "\n");
        if (d->count[k] == 0) continue;
        fprintf(fp, "%c %lld %u", d->pts != NULL ? 'P' : 'O', (long long)d->t_us[k], (unsigned)d->count[k]);
        for (uint16_t j = 0; j < d->count[k]; j++) {
            if (d->pts != NULL) {
                const lslam3_point_t *o = &d->pts[d->first[k] + j];
                for (int i = 0; i < 3; i++) fprintf(fp, " %.9g", (double)o->z[i]);
                for (int i = 0; i < 6; i++) fprintf(fp, " %.9g", (double)o->Q[i]);
                put_id(fp, o->id);
            } else {
                const lslam3_obs_t *o = &d->sph[d->first[k] + j];
                fprintf(fp, " %.9g %.9g %.9g", (double)o->range_m, (double)o->az_rad, (double)o->el_rad);
                put_id(fp, o->id);
            }
        }
        fprintf(fp, "\n");
    }
    int bad = ferror(fp);
    bad |= fclose(fp) != 0;
    if (d->has_truth && !bad) {
        snprintf(p, sizeof(p), "%s/truth.txt", dir);
        FILE *ft = fopen(p, "w");
        snprintf(p, sizeof(p), "%s/landmarks.txt", dir);
        FILE *fl = fopen(p, "w");
        if (ft == NULL || fl == NULL) {
            fprintf(stderr, "lslam: cannot write the truth files in %s: %s\n", dir, strerror(errno));
            if (ft) fclose(ft);
            if (fl) fclose(fl);
            return -1;
        }
        for (size_t k = 0; k < d->n; k++) {
            fprintf(ft, "%lld %.17g %.17g %.17g", (long long)d->t_us[k], d->p[k][0], d->p[k][1], d->p[k][2]);
            for (int i = 0; i < 9; i++) fprintf(ft, " %.17g", d->R[k][i]);
            fprintf(ft, "\n");
        }
        for (size_t j = 0; j < d->n_lm; j++) fprintf(fl, "%zu %.17g %.17g %.17g\n", j + 1, d->lm[j][0], d->lm[j][1], d->lm[j][2]);
        bad |= ferror(ft) || ferror(fl);
        bad |= fclose(ft) != 0;
        bad |= fclose(fl) != 0;
    }
    if (bad) {
        fprintf(stderr, "lslam: write error in %s\n", dir);
        return -1;
    }
    return 0;
}

/* ---- reading ------------------------------------------------------------------------------- */

static int parse_id(const char **s, uint32_t *id)
{
    while (**s == ' ' || **s == '\t') (*s)++;
    if (**s == '-' && ((*s)[1] == ' ' || (*s)[1] == '\t' || (*s)[1] == '\n' || (*s)[1] == '\r' || (*s)[1] == '\0')) {
        *id = LSLAM_ID_UNKNOWN;
        (*s)++;
        return 0;
    }
    int64_t v;
    if (tp_i64(s, &v) != 0 || v < 0 || v >= (int64_t)LSLAM_ID_UNKNOWN) return -1;
    *id = (uint32_t)v;
    return 0;
}

/* grow the step arrays to hold step k */
static int grow_steps(drive3_t *d, size_t *cap, size_t need)
{
    if (need <= *cap) return 0;
    size_t nc = *cap ? 2 * *cap : 1024;
    while (nc < need) nc *= 2;
    int64_t *t = realloc(d->t_us, nc * sizeof(*t));
    if (t) d->t_us = t;
    float (*u)[6] = realloc(d->u, nc * sizeof(*u));
    if (u) d->u = u;
    uint32_t *fi = realloc(d->first, nc * sizeof(*fi));
    if (fi) d->first = fi;
    uint16_t *co = realloc(d->count, nc * sizeof(*co));
    if (co) d->count = co;
    if (!t || !u || !fi || !co) return -1;
    *cap = nc;
    return 0;
}

static int grow_obs(drive3_t *d, size_t need)
{
    if (need <= d->obs_cap) return 0;
    size_t nc = d->obs_cap ? 2 * d->obs_cap : 4096;
    while (nc < need) nc *= 2;
    if (d->pts != NULL) {
        lslam3_point_t *p = realloc(d->pts, nc * sizeof(*p));
        if (p == NULL) return -1;
        d->pts = p;
    } else {
        lslam3_obs_t *p = realloc(d->sph, nc * sizeof(*p));
        if (p == NULL) return -1;
        d->sph = p;
    }
    d->obs_cap = nc;
    return 0;
}

/* an angle of the '# view' line within [lo, hi] degrees, or beyond by the float's rounding of
 * the bound as the writer prints it (float pi is 180.000005 deg) */
static int deg_within(double deg, double lo, double hi)
{
    return deg >= lo - 1e-4 && deg <= hi + 1e-4;
}

/* such an angle in radians, held to the float bounds the filter's check takes */
static float deg_to_rad(double deg, double lo, double hi)
{
    const float x = (float)(deg * M_PI / 180.0);
    const float l = (float)(lo * M_PI / 180.0), h = (float)(hi * M_PI / 180.0);
    return x < l ? l : x > h ? h : x;
}

static int read_log(drive3_t *d, log3_meta_t *m, FILE *fp, tp_ctx_t *c, int64_t *loop_t)
{
    char line[65536];
    size_t cap = 0;
    unsigned seen = 0; /* vehicle 1, sensor 2, noise 4, start 8 */
    int sensor_pts = -1;
    while (fgets(line, sizeof(line), fp) != NULL) {
        c->line++;
        if (strchr(line, '\n') == NULL && !feof(fp)) return tp_fail(c, "line too long");
        const char *s = line;
        if (c->line == 1) {
            if (strncmp(line, LOG3_MAGIC, strlen(LOG3_MAGIC)) != 0 || !tp_end(line + strlen(LOG3_MAGIC)))
                return tp_fail(c, "expected '" LOG3_MAGIC "' as the first line");
            continue;
        }
        if (tp_end(s)) continue;
        if (s[0] == '#') {
            char key[32] = "";
            int used = 0;
            if (sscanf(s + 1, "%31s%n", key, &used) != 1) continue;
            s += 1 + used;
            double v[12];
            if (d->n > 0 && (strcmp(key, "vehicle") == 0 || strcmp(key, "sensor") == 0 || strcmp(key, "noise") == 0 ||
                             strcmp(key, "start") == 0))
                return tp_fail(c, "a header line after the first record");
            if (strcmp(key, "scenario") == 0) {
                char name[64] = "";
                if (sscanf(s, "%63s", name) != 1) return tp_fail(c, "expected '# scenario NAME'");
                snprintf(m->scenario, sizeof(m->scenario), "%s", name);
            } else if (strcmp(key, "seed") == 0) {
                uint64_t sd;
                if (tp_u64(&s, &sd) != 0 || !tp_end(s)) return tp_fail(c, "expected '# seed N'");
                m->seed = sd;
            } else if (strcmp(key, "vehicle") == 0) {
                char name[16] = "";
                int n2 = 0;
                if ((seen & 1u) || sscanf(s, "%15s%n", name, &n2) != 1 || !tp_end(s + n2) ||
                    (strcmp(name, "airplane") != 0 && strcmp(name, "rigid") != 0))
                    return tp_fail(c, "expected one '# vehicle airplane|rigid'");
                d->motion = strcmp(name, "airplane") == 0 ? LSLAM3_MOTION_AIRPLANE : LSLAM3_MOTION_RIGID;
                seen |= 1u;
            } else if (strcmp(key, "sensor") == 0) {
                char name[16] = "";
                int n2 = 0;
                if ((seen & 2u) || sscanf(s, "%15s%n", name, &n2) != 1 ||
                    (strcmp(name, "spherical") != 0 && strcmp(name, "points") != 0))
                    return tp_fail(c, "expected one '# sensor spherical|points MAX_RANGE'");
                s += n2;
                if (tp_f64s(&s, v, 1) != 0 || !(v[0] > 0) || !tp_end(s))
                    return tp_fail(c, "expected one '# sensor spherical|points MAX_RANGE'");
                sensor_pts = strcmp(name, "points") == 0;
                m->max_range = (float)v[0];
                seen |= 2u;
            } else if (strcmp(key, "noise") == 0) {
                if ((seen & 4u) || tp_f64s(&s, v, 9) != 0 || !tp_end(s))
                    return tp_fail(c, "expected '# noise sv_x sv_y sv_z sw_x sw_y sw_z s_range s_az s_el'");
                for (int i = 0; i < 9; i++)
                    if (!(v[i] >= 0) || (i >= 6 && !(v[i] > 0))) return tp_fail(c, "noise must be >= 0 (measurement > 0)");
                for (int i = 0; i < 3; i++) {
                    m->sigma_v[i] = (float)v[i];
                    m->sigma_w[i] = (float)v[3 + i];
                }
                m->sigma_range = (float)v[6];
                m->sigma_az = (float)v[7];
                m->sigma_el = (float)v[8];
                seen |= 4u;
            } else if (strcmp(key, "start") == 0) {
                if ((seen & 8u) || tp_f64s(&s, v, 12) != 0 || !tp_end(s))
                    return tp_fail(c, "expected '# start x y z r00 r01 r02 r10 r11 r12 r20 r21 r22'");
                memcpy(d->start_p, v, sizeof(d->start_p));
                memcpy(d->start_R, &v[3], sizeof(d->start_R));
                seen |= 8u;
            } else if (strcmp(key, "loop") == 0) {
                if (tp_i64(&s, loop_t) != 0 || !tp_end(s)) return tp_fail(c, "expected '# loop T_US'");
            } else if (strcmp(key, "view") == 0) {
                /* AZ EL, and the centre direction YAW PITCH when given (else body X) */
                v[2] = v[3] = 0.0;
                const int ok = d->n == 0 && !(m->view_az > 0.0f) && tp_f64s(&s, v, 2) == 0 && v[0] > 0.0 &&
                               deg_within(v[0], 0.0, 360.0) && v[1] > 0.0 && deg_within(v[1], 0.0, 180.0) &&
                               (tp_end(s) || (tp_f64s(&s, &v[2], 2) == 0 && tp_end(s) && deg_within(v[2], -180.0, 180.0) &&
                                              deg_within(v[3], -90.0, 90.0)));
                if (!ok)
                    return tp_fail(c, "expected one '# view AZ_DEG EL_DEG [YAW_DEG PITCH_DEG]' before the records (0 < AZ <= "
                                      "360, 0 < EL <= 180, -180 <= YAW <= 180, -90 <= PITCH <= 90)");
                m->view_az = deg_to_rad(v[0], 0.0, 360.0);
                m->view_el = deg_to_rad(v[1], 0.0, 180.0);
                m->view_yaw = deg_to_rad(v[2], -180.0, 180.0);
                m->view_pitch = deg_to_rad(v[3], -90.0, 90.0);
            }
            continue; /* other '#' lines are comments */
        }
        if (seen != 15u) return tp_fail(c, "a record before the header lines (vehicle, sensor, noise, start)");
        const char kind = s[0];
        s++;
        int64_t t;
        if (tp_i64(&s, &t) != 0) return tp_fail(c, "expected a record 'U|O|P T_US ...'");
        if (kind == 'U') {
            const int nu = d->motion == LSLAM3_MOTION_AIRPLANE ? 3 : 6;
            double v[6];
            if (tp_f64s(&s, v, nu) != 0 || !tp_end(s))
                return tp_fail(c, nu == 3 ? "expected 'U T_US v wx wy'" : "expected 'U T_US vx vy vz wx wy wz'");
            if (d->n > 0 && t <= d->t_us[d->n - 1]) return tp_fail(c, "time must increase from one control to the next");
            if (grow_steps(d, &cap, d->n + 1) != 0) return tp_fail(c, "out of memory");
            d->t_us[d->n] = t;
            memset(d->u[d->n], 0, sizeof(d->u[0]));
            for (int i = 0; i < nu; i++) d->u[d->n][i] = (float)v[i];
            d->first[d->n] = (uint32_t)d->n_obs;
            d->count[d->n] = 0;
            d->n++;
        } else if (kind == 'O' || kind == 'P') {
            if ((kind == 'P') != sensor_pts) return tp_fail(c, sensor_pts ? "a 'P' log has no 'O' scans" : "an 'O' log has no 'P' scans");
            if (d->n == 0 || t != d->t_us[d->n - 1] || d->count[d->n - 1] != 0)
                return tp_fail(c, "a scan must follow its step's control, at the same time, one per step");
            int64_t nob;
            if (tp_i64(&s, &nob) != 0 || nob < 0 || nob > LSLAM3_MAX_OBS)
                return tp_fail(c, "expected the number of observations (0..LSLAM3_MAX_OBS)");
            if (grow_obs(d, d->n_obs + (size_t)nob) != 0) return tp_fail(c, "out of memory");
            for (int64_t j = 0; j < nob; j++) {
                double v[9];
                uint32_t id;
                if (kind == 'P') {
                    if (tp_f64s(&s, v, 9) != 0 || parse_id(&s, &id) != 0)
                        return tp_fail(c, "expected n times 'x y z qxx qxy qxz qyy qyz qzz id' ('-': no id)");
                    lslam3_point_t *o = &d->pts[d->n_obs + (size_t)j];
                    for (int i = 0; i < 3; i++) o->z[i] = (float)v[i];
                    for (int i = 0; i < 6; i++) o->Q[i] = (float)v[3 + i];
                    o->id = id;
                } else {
                    if (tp_f64s(&s, v, 3) != 0 || parse_id(&s, &id) != 0)
                        return tp_fail(c, "expected n times 'range az el id' ('-': no id)");
                    lslam3_obs_t *o = &d->sph[d->n_obs + (size_t)j];
                    o->range_m = (float)v[0];
                    o->az_rad = (float)v[1];
                    o->el_rad = (float)v[2];
                    o->id = id;
                }
            }
            if (!tp_end(s)) return tp_fail(c, "more values than the scan's count");
            d->count[d->n - 1] = (uint16_t)nob;
            d->n_obs += (size_t)nob;
        } else {
            return tp_fail(c, "unknown record (U, O, P)");
        }
    }
    if (c->line == 0) return tp_fail(c, "empty file");
    if (seen != 15u) return tp_fail(c, "the header lines vehicle, sensor, noise and start are required");
    if (d->n == 0) return tp_fail(c, "no control record");
    return 0;
}

static int read_truth(drive3_t *d, const char *dir, char *err, size_t errlen)
{
    char p[4300];
    snprintf(p, sizeof(p), "%s/truth.txt", dir);
    FILE *ft = fopen(p, "r");
    if (ft == NULL) return 1; /* no truth */
    tp_ctx_t c = {p, 0, err, errlen};
    d->p = calloc(d->n, sizeof(*d->p));
    d->R = calloc(d->n, sizeof(*d->R));
    int rc = d->p && d->R ? 0 : tp_fail(&c, "out of memory");
    char line[1024];
    size_t k = 0;
    while (rc == 0 && fgets(line, sizeof(line), ft) != NULL) {
        c.line++;
        const char *s = line;
        if (tp_end(s)) continue;
        int64_t t;
        double v[12];
        if (tp_i64(&s, &t) != 0 || tp_f64s(&s, v, 12) != 0 || !tp_end(s)) {
            rc = tp_fail(&c, "expected 'T_US x y z r00 .. r22'");
        } else if (k >= d->n) {
            snprintf(err, errlen, "%s/log.txt: cut short of its truth: it ends after its %zu steps, %s goes on from "
                     "line %ld", dir, d->n, p, c.line);
            rc = -1;
        } else if (t != d->t_us[k]) {
            rc = tp_fail(&c, "one truth line per step, at its control's time");
        } else {
            memcpy(d->p[k], v, sizeof(d->p[0]));
            memcpy(d->R[k], &v[3], sizeof(d->R[0]));
            k++;
        }
    }
    fclose(ft);
    if (rc == 0 && k != d->n) {
        c.line++;
        rc = tp_fail(&c, "fewer truth lines than steps");
    }
    if (rc != 0) return -1;
    snprintf(p, sizeof(p), "%s/landmarks.txt", dir);
    FILE *fl = fopen(p, "r");
    if (fl != NULL) {
        tp_ctx_t cl = {p, 0, err, errlen};
        size_t cap = 0;
        while (rc == 0 && fgets(line, sizeof(line), fl) != NULL) {
            cl.line++;
            const char *s = line;
            if (tp_end(s)) continue;
            int64_t id;
            double v[3];
            if (tp_i64(&s, &id) != 0 || id != (int64_t)d->n_lm + 1 || tp_f64s(&s, v, 3) != 0 || !tp_end(s)) {
                rc = tp_fail(&cl, "expected 'ID x y z', ids 1, 2, ... in order");
                break;
            }
            if (d->n_lm == cap) {
                cap = cap ? 2 * cap : 256;
                double (*lm)[3] = realloc(d->lm, cap * sizeof(*lm));
                if (lm == NULL) {
                    rc = tp_fail(&cl, "out of memory");
                    break;
                }
                d->lm = lm;
            }
            memcpy(d->lm[d->n_lm++], v, sizeof(v));
        }
        fclose(fl);
    }
    return rc;
}

int log3_read_dir(drive3_t *d, log3_meta_t *m, const char *path, char *err, size_t errlen)
{
    memset(d, 0, sizeof(*d));
    memset(m, 0, sizeof(*m));
    d->loop_step = DRIVE3_NO_LOOP;
    char p[4200];
    log_path(path, p, sizeof(p));
    FILE *fp = fopen(p, "r");
    if (fp == NULL) {
        snprintf(err, errlen, "cannot read %s: %s", p, strerror(errno));
        return -1;
    }
    tp_ctx_t c = {p, 0, err, errlen};
    int64_t loop_t = INT64_MIN;
    /* the observation array's kind from the header: read it first */
    char line[256];
    int pts = 0;
    while (fgets(line, sizeof(line), fp) != NULL) {
        if (strncmp(line, "# sensor points", 15) == 0) pts = 1;
        if (line[0] != '#') break;
    }
    rewind(fp);
    d->obs_cap = 0;
    if (pts) {
        d->pts = malloc(sizeof(*d->pts));
    } else {
        d->sph = malloc(sizeof(*d->sph));
    }
    d->lm = malloc(sizeof(*d->lm));
    int rc = (d->pts || d->sph) && d->lm ? read_log(d, m, fp, &c, &loop_t) : tp_fail(&c, "out of memory");
    fclose(fp);
    if (rc == 0) {
        char dir[4200];
        snprintf(dir, sizeof(dir), "%s", p);
        char *slash = strrchr(dir, '/');
        if (slash != NULL) {
            *slash = '\0';
        } else {
            snprintf(dir, sizeof(dir), ".");
        }
        const int tr = read_truth(d, dir, err, errlen);
        rc = tr < 0 ? -1 : 0;
        d->has_truth = tr == 0;
        if (tr > 0) {
            free(d->p);
            free(d->R);
            d->p = NULL;
            d->R = NULL;
        }
    }
    if (rc == 0 && loop_t != INT64_MIN) {
        for (size_t k = 0; k < d->n; k++)
            if (d->t_us[k] == loop_t) d->loop_step = k;
        if (d->loop_step == DRIVE3_NO_LOOP) {
            snprintf(err, errlen, "%s: '# loop' names no control's time", p);
            rc = -1;
        }
    }
    if (rc != 0) drive3_free(d);
    return rc;
}
