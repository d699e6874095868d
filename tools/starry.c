/* Starry Night (UTIAS AER1513 dataset 3): reader, stereo triangulation, and the 6-DoF run
 * against Vicon. See starry.h and docs/datasets.md. */
#include "starry.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "lslam/model3.h"
#include "stats.h"

int starry_triangulate(const starry_cam_t *c, const double px[4], float z[3], float Q[6])
{
    const double d = px[0] - px[2]; /* disparity ul - ur = fu b / z */
    if (!(d > 0.5)) {
        return -1;
    }
    const double b = c->b;
    const double vm = 0.5 * (px[1] + px[3]);
    /* camera frame (x right, y down, z ahead) */
    const double pc[3] = {(px[0] - c->cu) * b / d, (vm - c->cv) * c->fu * b / (c->fv * d), c->fu * b / d};
    /* d pc / d (ul, vl, ur, vr) */
    const double d2 = d * d;
    const double J[3][4] = {
        {b / d - (px[0] - c->cu) * b / d2, 0.0, (px[0] - c->cu) * b / d2, 0.0},
        {-(vm - c->cv) * c->fu * b / (c->fv * d2), 0.5 * c->fu * b / (c->fv * d), (vm - c->cv) * c->fu * b / (c->fv * d2),
         0.5 * c->fu * b / (c->fv * d)},
        {-c->fu * b / d2, 0.0, c->fu * b / d2, 0.0},
    };
    double Qc[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double s = 0.0;
            for (int k = 0; k < 4; k++) s += J[i][k] * c->y_var[k] * J[j][k];
            Qc[i][j] = s;
        }
    /* vehicle frame: p_v = C_c_v^T p_c + rho, Q_v = C_c_v^T Q_c C_c_v */
    const double *C = c->C_c_v;
    double Qv[3][3];
    for (int i = 0; i < 3; i++) {
        double s = c->rho[i];
        for (int k = 0; k < 3; k++) s += C[3 * k + i] * pc[k];
        z[i] = (float)s;
        for (int j = 0; j < 3; j++) {
            double q = 0.0;
            for (int k = 0; k < 3; k++)
                for (int l = 0; l < 3; l++) q += C[3 * k + i] * Qc[k][l] * C[3 * l + j];
            Qv[i][j] = q;
        }
    }
    const int idx[6][2] = {{0, 0}, {0, 1}, {0, 2}, {1, 1}, {1, 2}, {2, 2}};
    for (int k = 0; k < 6; k++) Q[k] = (float)Qv[idx[k][0]][idx[k][1]];
    return 0;
}

/* ---- reading ----------------------------------------------------------------------------- */
typedef struct {
    FILE *fp;
    char path[4200];
    long line;
    char buf[1024];
} rd_t;

static int rd_open(rd_t *r, const char *root, const char *name, char *err, size_t n)
{
    snprintf(r->path, sizeof(r->path), "%s/utias_aer1513/text/%s", root, name);
    r->line = 0;
    r->fp = fopen(r->path, "r");
    if (r->fp == NULL) {
        snprintf(err, n, "cannot read %s: %s (set --data DIR or LSLAM_DATA to the data root; docs/datasets.md)",
                 r->path, strerror(errno));
        return -1;
    }
    return 0;
}

/* the next non-empty line; 0 at the end */
static int rd_next(rd_t *r)
{
    while (fgets(r->buf, sizeof(r->buf), r->fp) != NULL) {
        r->line++;
        const char *s = r->buf;
        while (*s == ' ' || *s == '\t') s++;
        if (*s != '\n' && *s != '\r' && *s != '\0') return 1;
    }
    return 0;
}

static int rd_fail(rd_t *r, char *err, size_t n, const char *what)
{
    snprintf(err, n, "%s:%ld: %s", r->path, r->line, what);
    fclose(r->fp);
    r->fp = NULL;
    return -1;
}

/* exactly `want` finite numbers on the current line after an optional key; 0 on success */
static int numbers(const char *s, double *v, int want)
{
    char *end;
    for (int i = 0; i < want; i++) {
        v[i] = strtod(s, &end);
        if (end == s || !isfinite(v[i])) return -1;
        s = end;
    }
    while (*s == ' ' || *s == '\t' || *s == '\r' || *s == '\n') s++;
    return *s == '\0' ? 0 : -1;
}

static int read_params(const char *root, starry_t *s, char *err, size_t n)
{
    rd_t r;
    if (rd_open(&r, root, "ds3_params.txt", err, n) != 0) return -1;
    unsigned seen = 0;
    static const struct {
        const char *key;
        int count;
    } keys[] = {{"fu", 1}, {"fv", 1}, {"cu", 1}, {"cv", 1}, {"b", 1}, {"C_c_v(row-major)", 9},
                {"rho_v_c_v", 3}, {"w_var", 3}, {"v_var", 3}, {"y_var", 4}};
    while (rd_next(&r)) {
        char key[32];
        int used = 0;
        if (sscanf(r.buf, "%31s%n", key, &used) != 1) return rd_fail(&r, err, n, "expected 'key values'");
        int k = 0;
        while (k < 10 && strcmp(key, keys[k].key) != 0) k++;
        if (k == 10) return rd_fail(&r, err, n, "unknown key");
        double v[9];
        if (numbers(r.buf + used, v, keys[k].count) != 0) return rd_fail(&r, err, n, "wrong count of finite values");
        starry_cam_t *c = &s->cam;
        switch (k) {
        case 0: c->fu = v[0]; break;
        case 1: c->fv = v[0]; break;
        case 2: c->cu = v[0]; break;
        case 3: c->cv = v[0]; break;
        case 4: c->b = v[0]; break;
        case 5: memcpy(c->C_c_v, v, sizeof(c->C_c_v)); break;
        case 6: memcpy(c->rho, v, sizeof(c->rho)); break;
        case 7: memcpy(s->w_var, v, sizeof(s->w_var)); break;
        case 8: memcpy(s->v_var, v, sizeof(s->v_var)); break;
        default: memcpy(c->y_var, v, sizeof(c->y_var)); break;
        }
        seen |= 1u << k;
    }
    fclose(r.fp);
    if (seen != 0x3FFu) {
        snprintf(err, n, "%s: a key is missing (fu fv cu cv b C_c_v rho_v_c_v w_var v_var y_var)", r.path);
        return -1;
    }
    if (!(s->cam.fu > 0 && s->cam.fv > 0 && s->cam.b > 0)) {
        snprintf(err, n, "%s: fu, fv and b must be > 0", r.path);
        return -1;
    }
    for (int i = 0; i < 4; i++) {
        if (!(s->cam.y_var[i] > 0) || (i < 3 && !(s->w_var[i] > 0 && s->v_var[i] > 0))) {
            snprintf(err, n, "%s: the variances must be > 0", r.path);
            return -1;
        }
    }
    return 0;
}

/* Barfoot's C = cos(p) 1 + (1 - cos(p)) a a^T - sin(p) a^ (world to vehicle), as R = C^T */
static void axis_angle_R(const double th[3], double R[9])
{
    const double p = sqrt(th[0] * th[0] + th[1] * th[1] + th[2] * th[2]);
    double a[3] = {1, 0, 0};
    if (p > 1e-12) {
        for (int i = 0; i < 3; i++) a[i] = th[i] / p;
    }
    const double cp = cos(p), sp = sin(p);
    const double ax[9] = {0, -a[2], a[1], a[2], 0, -a[0], -a[1], a[0], 0};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            const double C = (i == j ? cp : 0.0) + (1 - cp) * a[i] * a[j] - sp * ax[3 * i + j];
            R[3 * j + i] = C; /* transposed */
        }
}

void starry_free(starry_t *s)
{
    drive3_free(&s->d);
    memset(s, 0, sizeof(*s));
}

int starry_read(const char *root, starry_t *s, char *err, size_t n)
{
    memset(s, 0, sizeof(*s));
    if (read_params(root, s, err, n) != 0) return -1;
    enum { CAP = 100000 };
    drive3_t *d = &s->d;
    if (drive3_alloc(d, CAP, 32, 16384, 1) != 0) {
        snprintf(err, n, "out of memory");
        starry_free(s);
        return -1;
    }
    d->motion = LSLAM3_MOTION_RIGID;
    d->n = 0;
    d->n_lm = 0;
    rd_t r;
    /* ground truth: k t theta1 theta2 theta3 rx ry rz, k = 1, 2, ... */
    if (rd_open(&r, root, "ds3_groundtruth.txt", err, n) != 0) goto fail;
    while (rd_next(&r)) {
        double v[8];
        if (numbers(r.buf, v, 8) != 0) {
            rd_fail(&r, err, n, "expected 'k t theta1 theta2 theta3 rx ry rz'");
            goto fail;
        }
        if (v[0] != (double)(d->n + 1) || d->n >= CAP) {
            rd_fail(&r, err, n, "steps must be numbered 1, 2, ... in order");
            goto fail;
        }
        if (d->n > 0 && !(v[1] * 1e6 > (double)d->t_us[d->n - 1])) {
            rd_fail(&r, err, n, "time must increase");
            goto fail;
        }
        d->t_us[d->n] = (int64_t)llround(v[1] * 1e6);
        axis_angle_R(&v[2], d->R[d->n]);
        memcpy(d->p[d->n], &v[5], sizeof(d->p[0]));
        d->n++;
    }
    fclose(r.fp);
    if (d->n < 2) {
        snprintf(err, n, "%s: fewer than two steps", r.path);
        goto fail;
    }
    /* IMU and speeds: k t wx wy wz vx vy vz (vehicle frame), one per step */
    if (rd_open(&r, root, "ds3_imu_speeds.txt", err, n) != 0) goto fail;
    size_t k = 0;
    while (rd_next(&r)) {
        double v[8];
        if (numbers(r.buf, v, 8) != 0 || k >= d->n || v[0] != (double)(k + 1) ||
            llround(v[1] * 1e6) != d->t_us[k]) {
            rd_fail(&r, err, n, "expected 'k t wx wy wz vx vy vz' for the ground truth's step k at its time");
            goto fail;
        }
        for (int i = 0; i < 3; i++) {
            d->u[k][i] = (float)v[5 + i];
            d->u[k][3 + i] = (float)v[2 + i];
        }
        k++;
    }
    fclose(r.fp);
    if (k != d->n) {
        snprintf(err, n, "%s: %zu steps, the ground truth has %zu", r.path, k, d->n);
        goto fail;
    }
    /* landmarks: j x y z */
    if (rd_open(&r, root, "ds3_landmarks.txt", err, n) != 0) goto fail;
    while (rd_next(&r)) {
        double v[4];
        if (numbers(r.buf, v, 4) != 0 || v[0] != (double)(d->n_lm + 1) || d->n_lm >= 32) {
            rd_fail(&r, err, n, "expected 'j x y z', j = 1, 2, ... (at most 32)");
            goto fail;
        }
        memcpy(d->lm[d->n_lm++], &v[1], 3 * sizeof(double));
    }
    fclose(r.fp);
    /* stereo: k t j ul vl ur vr, by step */
    size_t cap = d->obs_cap;
    if (rd_open(&r, root, "ds3_stereo_obs.txt", err, n) != 0) goto fail;
    size_t last_k = 0;
    while (rd_next(&r)) {
        double v[7];
        if (numbers(r.buf, v, 7) != 0 || !(v[0] >= 1 && v[0] <= (double)d->n && v[0] == floor(v[0])) ||
            !(v[2] >= 1 && v[2] <= (double)d->n_lm && v[2] == floor(v[2]))) {
            rd_fail(&r, err, n, "expected 'k t j ul vl ur vr' with a known step and landmark");
            goto fail;
        }
        const size_t ks = (size_t)v[0] - 1;
        if (ks < last_k || llround(v[1] * 1e6) != d->t_us[ks]) {
            rd_fail(&r, err, n, "observations must be in step order, at their step's time");
            goto fail;
        }
        last_k = ks;
        lslam3_point_t pt;
        if (starry_triangulate(&s->cam, &v[3], pt.z, pt.Q) != 0 ||
            pt.z[0] * pt.z[0] + pt.z[1] * pt.z[1] + pt.z[2] * pt.z[2] > 400.0f) {
            s->refused++;
            continue;
        }
        if (d->count[ks] == 0) d->first[ks] = (uint32_t)d->n_obs;
        if (d->count[ks] >= LSLAM3_MAX_OBS) {
            s->refused++;
            continue;
        }
        if (d->n_obs == cap) {
            cap *= 2;
            lslam3_point_t *o = realloc(d->pts, cap * sizeof(*o));
            if (o == NULL) {
                rd_fail(&r, err, n, "out of memory");
                goto fail;
            }
            d->pts = o;
            d->obs_cap = cap;
        }
        pt.id = (uint32_t)v[2];
        d->pts[d->n_obs++] = pt;
        d->count[ks]++;
    }
    fclose(r.fp);
    return 0;
fail:
    starry_free(s);
    return -1;
}

/* ---- the run -------------------------------------------------------------------------------- */
void starry_params(const starry_t *s, lslam3_params_t *prm)
{
    lslam3_params_default(prm);
    prm->motion = LSLAM3_MOTION_RIGID;
    for (int i = 0; i < 3; i++) {
        prm->sigma_v_mps[i] = (float)sqrt(s->v_var[i]);
        prm->sigma_w_rps[i] = (float)sqrt(s->w_var[i]);
    }
    prm->max_obs_range_m = 20.0f;
    /* the camera's view, for the negative evidence and the misses in the weights (off unless
     * asked for): the image's width and height as angles, 2 atan(cu / fu) by 2 atan(cv / fv),
     * about the optical axis in the vehicle frame (C_c_v's third row: the camera looks along
     * the vehicle's -x); 2 m deep (95 % of the stereo points are nearer; a marker in the image
     * farther than that is found in under a quarter of the frames), a margin of 0.1 m (the
     * markers are 0.5 m apart, the camera 0.1 m from the vehicle's origin) */
    const double *axis = &s->cam.C_c_v[6];
    const double up = axis[2] < -1.0 ? -1.0 : axis[2] > 1.0 ? 1.0 : axis[2];
    prm->view_range_m = 2.0f;
    prm->view_az_rad = (float)(2.0 * atan(s->cam.cu / s->cam.fu));
    prm->view_el_rad = (float)(2.0 * atan(s->cam.cv / s->cam.fv));
    prm->view_yaw_rad = (float)atan2(axis[1], axis[0]);
    prm->view_pitch_rad = (float)asin(up);
    prm->view_margin_m = 0.1f;
    /* the real-data rule of the planar drives (victoria-park.conf), unchanged in 3-D: an
     * unexplained point within d^2 30 of a landmark (the gate 14.16) ignored, not a new one; a
     * new landmark tentative until seen 3 times, deleted after 5 misses in the camera's view */
    prm->new_chi2 = 30.0f;
    prm->promote_hits = 3u;
    prm->delete_misses = 5u;
}

int starry_run(const starry_t *s, uint16_t particles, uint64_t seed, int known_association, FILE *trajectory,
               drive3_result_t *res, char *err, size_t errlen)
{
    lslam3_params_t prm;
    starry_params(s, &prm);
    prm.n_particles = particles;
    prm.known_association = (uint8_t)known_association;
    return drive3_run(&s->d, &prm, seed, trajectory, res, err, errlen);
}
