/* The 3-D simulator (sim3.h, docs/simulator.md). */
#include "sim3.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lslam/rng.h"

const char *const sim3_scenario_names[] = {"3d-noloop", "3d-loop32", "3d-loop64", NULL};

int sim3_is(const char *name)
{
    for (int i = 0; name != NULL && sim3_scenario_names[i] != NULL; i++) {
        if (strcmp(name, sim3_scenario_names[i]) == 0) return 1;
    }
    return 0;
}

#define DEG (M_PI / 180.0)

/* a manoeuvre: constant rates, plus a roll oscillation of +-roll_amp_deg with `cycles` whole
 * periods over the segment (a cosine roll rate: the roll swings about its value at the start and
 * ends where it began) */
typedef struct {
    double dur_s, wx_dps, wy_dps, roll_amp_deg, cycles;
} seg_t;

/* 3d-noloop: straight, climb, level, a banked turn left, level, a banked turn right: an S on a
 * 3-D curve, 40 s at 0.5 m/s */
static const seg_t k_noloop[] = {
    {4, 0, 0, 0, 0},   {2, 0, -10, 0, 0},  {3, 0, 0, 0, 0},   {2, 0, 10, 0, 0},  {2, 22.5, 0, 0, 0},
    {6, 0, -12, 0, 0}, {2, -22.5, 0, 0, 0}, {3, 0, 0, 0, 0},  {2, -22.5, 0, 0, 0}, {6, 0, -12, 0, 0},
    {2, 22.5, 0, 0, 0}, {6, 0, 0, 0, 0},
};
/* a loop: roll in to 65 deg, one turn at a constant pitch rate with roll manoeuvres (three whole
 * swings of +-10 deg), roll out; the turn is about the banked body Y axis, so the circle lies in
 * a plane tilted 25 deg from the horizontal */
#define LOOP(T) {{2, 32.5, 0, 0, 0}, {(T), 0, -360.0 / (T), 10.0, 3}, {2, -32.5, 0, 0, 0}}
static const seg_t k_loop32[] = LOOP(60.0);
static const seg_t k_loop64[] = LOOP(124.0);

typedef struct {
    const char *name;
    const seg_t *seg;
    size_t n_seg;
    size_t landmarks;
    uint64_t map_seed;
    int loop;
} scen_t;

static const scen_t k_scen[] = {
    {"3d-noloop", k_noloop, sizeof(k_noloop) / sizeof(k_noloop[0]), 197, 101, 0},
    {"3d-loop32", k_loop32, 3, 211, 102, 1},
    {"3d-loop64", k_loop64, 3, 270, 103, 1},
};

/* R <- R exp([w]x) in double (Rodrigues), the truth's own rotation code */
static void rot_body(double R[9], const double w[3])
{
    const double th = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    double E[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    if (th > 0.0) {
        const double k[3] = {w[0] / th, w[1] / th, w[2] / th};
        const double K[9] = {0, -k[2], k[1], k[2], 0, -k[0], -k[1], k[0], 0};
        const double s = sin(th), c = 1.0 - cos(th);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                double kk = 0.0;
                for (int l = 0; l < 3; l++) kk += K[3 * i + l] * K[3 * l + j];
                E[3 * i + j] += s * K[3 * i + j] + c * kk;
            }
    }
    double out[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double v = 0.0;
            for (int l = 0; l < 3; l++) v += R[3 * i + l] * E[3 * l + j];
            out[3 * i + j] = v;
        }
    memcpy(R, out, sizeof(out));
}

/* the commanded rates at time t into the segment */
static void seg_rates(const seg_t *s, double t, double w[3])
{
    w[0] = s->wx_dps * DEG;
    if (s->cycles > 0) {
        const double f = 2.0 * M_PI * s->cycles / s->dur_s;
        w[0] += s->roll_amp_deg * DEG * f * cos(f * t);
    }
    w[1] = s->wy_dps * DEG;
    w[2] = 0.0;
}

static double gauss(lslam_rng_t *r)
{
    return (double)lslam_rng_normal(r);
}

void sim3_params(const sim3_config_t *c, lslam3_params_t *prm)
{
    lslam3_params_default(prm);
    prm->motion = LSLAM3_MOTION_AIRPLANE;
    for (int i = 0; i < 3; i++) {
        prm->sigma_v_mps[i] = (float)c->sigma_v_mps;
        prm->sigma_w_rps[i] = (float)c->sigma_w_rps;
    }
    prm->sigma_range_m = (float)c->sigma_range_m;
    prm->sigma_az_rad = (float)c->sigma_az_rad;
    prm->sigma_el_rad = (float)c->sigma_el_rad;
    prm->max_obs_range_m = (float)(2.0 * c->range_m);
    prm->view_range_m = (float)c->range_m; /* the view, for the negative evidence (delete_misses) */
    prm->view_az_rad = prm->view_el_rad = (float)(2.0 * c->half_fov_rad);
}

/* the body-frame point of world point t seen from (p, R) */
static void to_body(const double p[3], const double R[9], const double t[3], double b[3])
{
    for (int i = 0; i < 3; i++) {
        b[i] = 0.0;
        for (int k = 0; k < 3; k++) b[i] += R[3 * k + i] * (t[k] - p[k]);
    }
}

int sim3_make(const char *name, uint64_t seed, drive3_t *d, sim3_config_t *cfg, sim3_info_t *info, char *err,
              size_t errlen)
{
    return sim3_make_impaired(name, seed, NULL, d, cfg, info, err, errlen);
}

/* a uniform draw in [0, 1) in double */
static double unif(lslam_rng_t *r)
{
    return (double)lslam_rng_uniform(r);
}

int sim3_make_impaired(const char *name, uint64_t seed, const sim3_impair_t *imp, drive3_t *d, sim3_config_t *cfg,
                       sim3_info_t *info, char *err, size_t errlen)
{
    const sim3_impair_t none = {0.0, 0.0, 0.0, 0.0, 0.0};
    if (imp == NULL) imp = &none;
    if (!(imp->clutter >= 0.0 && imp->clutter <= 50.0) || !(imp->p_detect >= 0.0 && imp->p_detect <= 1.0) ||
        !(imp->outlier_p >= 0.0 && imp->outlier_p <= 1.0) || !(imp->outlier_k >= 0.0 && imp->outlier_k <= 1000.0) ||
        !(imp->miss_persist >= 0.0 && imp->miss_persist < 1.0)) {
        snprintf(err, errlen, "impairments out of range (clutter [0, 50], p_detect [0, 1], outliers P [0, 1], K [0, 1000], "
                              "miss_persist [0, 1))");
        return -1;
    }
    const double p_det = imp->p_detect > 0.0 ? imp->p_detect : 1.0;
    /* the impairments' own stream: the clean drive's draws untouched */
    lslam_rng_t ir;
    lslam_rng_seed(&ir, seed ^ 0x5eed3dc1u);
    const scen_t *sc = NULL;
    for (size_t i = 0; i < sizeof(k_scen) / sizeof(k_scen[0]); i++) {
        if (name != NULL && strcmp(name, k_scen[i].name) == 0) sc = &k_scen[i];
    }
    if (sc == NULL) {
        snprintf(err, errlen, "unknown 3-D scenario '%s' (3d-noloop, 3d-loop32, 3d-loop64)", name ? name : "");
        return -1;
    }
    memset(cfg, 0, sizeof(*cfg));
    memset(info, 0, sizeof(*info));
    cfg->dt_s = 0.2;
    cfg->speed_mps = 0.5;
    cfg->sigma_v_mps = 0.05;
    cfg->sigma_w_rps = 1.0 * DEG;
    cfg->sigma_range_m = 0.1;
    cfg->sigma_az_rad = cfg->sigma_el_rad = 3.0 * DEG;
    cfg->range_m = 4.0;
    cfg->half_fov_rad = 60.0 * DEG;
    double total = 0.0;
    for (size_t i = 0; i < sc->n_seg; i++) total += sc->seg[i].dur_s;
    const size_t n = (size_t)llround(total / cfg->dt_s) + 1u;
    cfg->steps = n;
    cfg->landmarks = sc->landmarks;
    if (drive3_alloc(d, n, sc->landmarks, n * LSLAM3_MAX_OBS, 0) != 0) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    d->motion = LSLAM3_MOTION_AIRPLANE;
    /* the truth: commanded controls held over each step, 20 sub-steps (midpoint rotation) */
    double p[3] = {0, 0, 0}, R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    double (*wcmd)[3] = calloc(n, sizeof(*wcmd));
    if (wcmd == NULL) {
        drive3_free(d);
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    size_t seg = 0, loop_start = 0;
    double seg_t0 = 0.0, zmin = 0.0, zmax = 0.0;
    for (size_t k = 0; k < n; k++) {
        const double t = (double)k * cfg->dt_s;
        while (seg + 1 < sc->n_seg && t >= seg_t0 + sc->seg[seg].dur_s - 1e-9) {
            seg_t0 += sc->seg[seg].dur_s;
            seg++;
            if (seg == 1) loop_start = k;
        }
        d->t_us[k] = (int64_t)llround(t * 1e6);
        memcpy(d->p[k], p, sizeof(p));
        memcpy(d->R[k], R, sizeof(R));
        zmin = fmin(zmin, p[2]);
        zmax = fmax(zmax, p[2]);
        seg_rates(&sc->seg[seg], t - seg_t0, wcmd[k]);
        if (k + 1 == n) break;
        enum { SUB = 20 };
        const double h = cfg->dt_s / SUB;
        for (int s = 0; s < SUB; s++) {
            double w[3];
            seg_rates(&sc->seg[seg], t - seg_t0, w); /* held over the step, as the logged control */
            const double half[3] = {0.5 * h * w[0], 0.5 * h * w[1], 0.0};
            double Rm[9];
            memcpy(Rm, R, sizeof(Rm));
            rot_body(Rm, half);
            for (int i = 0; i < 3; i++) p[i] += cfg->speed_mps * h * Rm[3 * i];
            const double full[3] = {h * w[0], h * w[1], 0.0};
            rot_body(R, full);
            info->path_m += cfg->speed_mps * h;
        }
    }
    info->climb_m = zmax - zmin;
    /* the map: uniform in 4 m balls around the path, at least 0.5 m apart, fixed per scenario */
    lslam_rng_t mr;
    lslam_rng_seed(&mr, sc->map_seed);
    size_t placed = 0;
    for (int tries = 0; placed < sc->landmarks && tries < 1000000; tries++) {
        const size_t k = (size_t)(lslam_rng_uniform(&mr) * (float)n) % n;
        double o[3];
        do {
            for (int i = 0; i < 3; i++) o[i] = (2.0 * (double)lslam_rng_uniform(&mr) - 1.0) * cfg->range_m;
        } while (o[0] * o[0] + o[1] * o[1] + o[2] * o[2] > cfg->range_m * cfg->range_m);
        const double c[3] = {d->p[k][0] + o[0], d->p[k][1] + o[1], d->p[k][2] + o[2]};
        int ok = 1;
        for (size_t j = 0; j < placed && ok; j++) {
            const double dx = c[0] - d->lm[j][0], dy = c[1] - d->lm[j][1], dz = c[2] - d->lm[j][2];
            ok = dx * dx + dy * dy + dz * dz >= 0.25;
        }
        if (ok) memcpy(d->lm[placed++], c, sizeof(c));
    }
    d->n_lm = placed;
    /* noise: controls (the filter's input) and measurements */
    lslam_rng_t nr;
    lslam_rng_seed(&nr, seed);
    uint8_t *seen = calloc(placed > 0 ? placed : 1, 1);
    /* per landmark: the scan after the one it was last missed at (0: never), for miss_persist */
    size_t *miss_at = calloc(placed > 0 ? placed : 1, sizeof(*miss_at));
    if (miss_at == NULL) {
        free(seen);
        seen = NULL;
    }
    size_t scans = 0, obs = 0;
    for (size_t k = 0; k < n && seen != NULL; k++) {
        d->u[k][0] = (float)(cfg->speed_mps + cfg->sigma_v_mps * gauss(&nr));
        d->u[k][1] = (float)(wcmd[k][0] + cfg->sigma_w_rps * gauss(&nr));
        d->u[k][2] = (float)(wcmd[k][1] + cfg->sigma_w_rps * gauss(&nr));
        if (k == 0) continue; /* the first scan is taken one step in */
        /* in view: within range and both half-angles; the nearest LSLAM3_MAX_OBS kept */
        size_t idx[512];
        double rng[512];
        size_t m = 0, inview = 0;
        for (size_t j = 0; j < placed; j++) {
            double b[3];
            to_body(d->p[k], d->R[k], d->lm[j], b);
            const double r = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
            const double az = atan2(b[1], b[0]);
            const double el = atan2(b[2], hypot(b[0], b[1]));
            if (!(r <= cfg->range_m && fabs(az) <= cfg->half_fov_rad && fabs(el) <= cfg->half_fov_rad)) continue;
            inview++;
            if (m < 512) {
                idx[m] = j;
                rng[m++] = r;
            }
        }
        while (m > LSLAM3_MAX_OBS) { /* drop the farthest */
            size_t far = 0;
            for (size_t i = 1; i < m; i++) far = rng[i] > rng[far] ? i : far;
            idx[far] = idx[m - 1];
            rng[far] = rng[m - 1];
            m--;
            info->dropped++;
        }
        /* in landmark order (the sensor's sweep order is not modelled) */
        for (size_t a = 1; a < m; a++)
            for (size_t b = a; b > 0 && idx[b - 1] > idx[b]; b--) {
                const size_t ti = idx[b];
                idx[b] = idx[b - 1];
                idx[b - 1] = ti;
            }
        size_t written = 0;
        for (size_t i = 0; i < m; i++) {
            double b[3];
            to_body(d->p[k], d->R[k], d->lm[idx[i]], b);
            double e[3]; /* drawn in order (an initializer's order is unspecified) */
            e[0] = cfg->sigma_range_m * gauss(&nr);
            e[1] = cfg->sigma_az_rad * gauss(&nr);
            e[2] = cfg->sigma_el_rad * gauss(&nr);
            /* a landmark missed at the previous scan: missed again with miss_persist */
            const int again = imp->miss_persist > 0.0 && miss_at[idx[i]] != 0u && miss_at[idx[i]] == scans;
            const double p_i = again ? 1.0 - imp->miss_persist : p_det;
            if (p_i < 1.0 && unif(&ir) >= p_i) {
                miss_at[idx[i]] = scans + 1u;
                info->missed++;
                continue;
            }
            if (imp->outlier_p > 0.0 && unif(&ir) < imp->outlier_p) {
                const double sg[3] = {cfg->sigma_range_m, cfg->sigma_az_rad, cfg->sigma_el_rad};
                for (int c = 0; c < 3; c++) e[c] = imp->outlier_k * sg[c] * gauss(&ir); /* in order: a loop */
                info->outliers++;
            }
            lslam3_obs_t o;
            o.range_m = (float)(sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]) + e[0]);
            /* a sensor's angles: the azimuth wrapped, the elevation within +-90 deg (an
             * outlier's error can carry them past) */
            o.az_rad = (float)remainder(atan2(b[1], b[0]) + e[1], 2.0 * M_PI);
            o.el_rad = (float)fmax(-0.5 * M_PI, fmin(0.5 * M_PI, atan2(b[2], hypot(b[0], b[1])) + e[2]));
            o.id = (uint32_t)idx[i] + 1u;
            if (!(o.range_m > 0.05f)) o.range_m = 0.05f;
            (void)drive3_push_sph(d, k, &o);
            seen[idx[i]] = 1;
            written++;
        }
        /* false detections: a Poisson count, uniform in range and in both angles of the view */
        if (imp->clutter > 0.0) {
            const double lim = exp(-imp->clutter);
            for (double prod = unif(&ir); prod > lim; prod *= unif(&ir)) {
                lslam3_obs_t o;
                o.range_m = (float)(0.3 + (cfg->range_m - 0.3) * unif(&ir));
                o.az_rad = (float)((2.0 * unif(&ir) - 1.0) * cfg->half_fov_rad);
                o.el_rad = (float)((2.0 * unif(&ir) - 1.0) * cfg->half_fov_rad);
                o.id = LSLAM_ID_UNKNOWN;
                if (written >= LSLAM3_MAX_OBS) {
                    info->clutter_dropped++;
                    continue;
                }
                (void)drive3_push_sph(d, k, &o);
                info->clutter++;
                written++;
            }
        }
        if (inview > info->in_view_max) info->in_view_max = inview;
        scans++;
        obs += written;
    }
    if (seen == NULL) {
        free(miss_at);
        free(wcmd);
        drive3_free(d);
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    for (size_t j = 0; j < placed; j++) info->observed += seen[j];
    info->in_view_mean = scans > 0 ? (double)obs / (double)scans : 0.0;
    /* the loop closes where the vehicle comes back nearest the loop's start, in the second half */
    if (sc->loop) {
        double best = INFINITY;
        for (size_t k = n / 2; k < n; k++) {
            const double dx = d->p[k][0] - d->p[loop_start][0], dy = d->p[k][1] - d->p[loop_start][1],
                         dz = d->p[k][2] - d->p[loop_start][2];
            const double e = dx * dx + dy * dy + dz * dz;
            if (e < best) {
                best = e;
                d->loop_step = k;
            }
        }
    }
    free(seen);
    free(miss_at);
    free(wcmd);
    return 0;
}
