/* Pieces shared by the subcommands: tuning options, output formats, the run picture. */
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common.h"
#include "eval.h"
#include "svg.h"

lslam_filter_t *filter_alloc(void)
{
    lslam_filter_t *f = calloc(1, sizeof(lslam_filter_t));
    if (f == NULL) {
        fprintf(stderr, "lslam: cannot allocate the filter state (%zu bytes)\n", sizeof(lslam_filter_t));
    }
    return f;
}

void json_num(FILE *fp, double v)
{
    if (isfinite(v)) {
        fprintf(fp, "%.6g", v);
    } else {
        fputs("null", fp);
    }
}

void eval_assoc_print(FILE *fp, size_t landmarks, size_t true_lm, double ospa, const eval_assoc_t *a)
{
    fprintf(fp, "  map: %zu landmarks for %zu true, OSPA %.3f m (c 1 m, p 2); %zu copies of a true landmark "
                "mapped before, %zu false", landmarks, true_lm, ospa, a->copies, a->false_lm);
    if (a->unjudged > 0) fprintf(fp, ", %zu never observed by the heaviest particle", a->unjudged);
    fprintf(fp, "\n  association of the heaviest particle against the truth: %.1f %% right", 100.0 * a->right);
    if (isfinite(a->clutter_used)) fprintf(fp, ", %.1f %% of the false detections used", 100.0 * a->clutter_used);
    fputc('\n', fp);
}

void json_assoc(FILE *fp, const eval_assoc_t *a)
{
    json_field(fp, "association_right", a->right);
    json_field(fp, "clutter_used", a->clutter_used);
    fprintf(fp, ", \"map_copies\": %zu, \"map_false\": %zu", a->copies, a->false_lm);
}

void json_field(FILE *fp, const char *key, double v)
{
    fprintf(fp, ", \"%s\": ", key);
    json_num(fp, v);
}

int apply_smooth(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, run_opts_t *o)
{
    o->smooth = o->smooth || cli_has(v, spec, n, "smooth");
    const char *s = cli_get(v, spec, n, "batch-noise");
    if (s != NULL) {
        double val[2];
        size_t k = 0;
        if (cli_f64_list(cmd, "batch-noise", s, 0.0, 1e6, val, 2, &k) != 0 || k != 2 || !(val[0] > 0.0) || !(val[1] > 0.0) ||
            val[0] > 100.0 || val[1] > 90.0) {
            fprintf(stderr, "lslam %s: --batch-noise: give 'RANGE_M,BEARING_DEG', both positive\n", cmd);
            return -1;
        }
        o->batch_sigma_range_m = val[0];
        o->batch_sigma_bearing_rad = val[1] * M_PI / 180.0;
        o->smooth = 1;
    }
    return 0;
}

/* the filter tuning options: each sets one field of lslam_params_t, checked against a range */
typedef enum { T_U8, T_U16, T_F32, T_DEG } tune_type_t; /* T_DEG: given in degrees, a float in radians */
typedef struct {
    const char *opt;
    tune_type_t type;
    size_t off;
    double lo, hi;
} tune_opt_t;

static const tune_opt_t k_tune[] = {
    {"active", T_U16, offsetof(lslam_params_t, active_slots), 1, LSLAM_MAX_ACTIVE},
    {"window", T_U16, offsetof(lslam_params_t, active_window), 1, 65535},
    {"ess", T_F32, offsetof(lslam_params_t, resample_ess_frac), 0.0, 1.0},
    {"ci-split", T_U8, offsetof(lslam_params_t, ci_split), 0, 1},
    {"proposal", T_U8, offsetof(lslam_params_t, heading_proposal), 0, 1},
    {"cond", T_U8, offsetof(lslam_params_t, condition_translation), 0, 1},
    {"slip", T_F32, offsetof(lslam_params_t, slip_m2ps), 0.0, 100.0},
    {"weigh-ignored", T_U8, offsetof(lslam_params_t, weigh_ignored), 0, 1},
    {"promote", T_U8, offsetof(lslam_params_t, promote_hits), 1, 255},
    {"delete-misses", T_U8, offsetof(lslam_params_t, delete_misses), 0, 255},
    {"weigh-misses", T_F32, offsetof(lslam_params_t, p_detect), 0.0, 0.999},
    {"redetect", T_F32, offsetof(lslam_params_t, p_redetect), 0.0, 0.999},
    {"promote-scans", T_U8, offsetof(lslam_params_t, promote_scans), 0, 255},
    {"retire", T_U8, offsetof(lslam_params_t, retire_misses), 0, 255},
    {"retire-chi2", T_F32, offsetof(lslam_params_t, retire_chi2), 0.001, 1e6},
    {"band-new", T_U8, offsetof(lslam_params_t, band_new_scans), 0, 255},
    {"band-sep", T_F32, offsetof(lslam_params_t, band_new_sep_m), 0.0, 1e3},
    {"max-updates", T_U16, offsetof(lslam_params_t, max_updates), 0, LSLAM_MAX_OBS},
    {"sampled-assoc", T_U8, offsetof(lslam_params_t, sampled_association), 0, 1},
    {"joint", T_U8, offsetof(lslam_params_t, joint_compat), 0, 2},
    {"standstill", T_F32, offsetof(lslam_params_t, standstill_mps), 0.0, 10.0},
    {"standstill-rate", T_F32, offsetof(lslam_params_t, standstill_rps), 0.0, 10.0},
};

/* the ones the 6-DoF filter takes too, on its own parameters */
static const tune_opt_t k_tune3[] = {
    {"active", T_U16, offsetof(lslam3_params_t, active_slots), 1, LSLAM3_MAX_ACTIVE},
    {"window", T_U16, offsetof(lslam3_params_t, active_window), 0, 65535},
    {"max-updates", T_U16, offsetof(lslam3_params_t, max_updates), 0, LSLAM3_MAX_OBS},
    {"sampled-assoc", T_U8, offsetof(lslam3_params_t, sampled_association), 0, 1},
    {"joint", T_U8, offsetof(lslam3_params_t, joint_compat), 0, 2},
    {"ess", T_F32, offsetof(lslam3_params_t, resample_ess_frac), 0.0, 1.0},
    {"retire", T_U8, offsetof(lslam3_params_t, retire_misses), 0, 255},
    {"retire-chi2", T_F32, offsetof(lslam3_params_t, retire_chi2), 0.001, 1e6},
    {"band-new", T_U8, offsetof(lslam3_params_t, band_new_scans), 0, 255},
    {"band-sep", T_F32, offsetof(lslam3_params_t, band_new_sep_m), 0.0, 1e3},
    {"revisit", T_U8, offsetof(lslam3_params_t, revisit_min), 0, 255},
    {"promote", T_U8, offsetof(lslam3_params_t, promote_hits), 1, 255},
    {"promote-scans", T_U8, offsetof(lslam3_params_t, promote_scans), 0, 255},
    {"delete-misses", T_U8, offsetof(lslam3_params_t, delete_misses), 0, 255},
    {"weigh-misses", T_F32, offsetof(lslam3_params_t, p_detect), 0.0, 0.999},
    {"redetect", T_F32, offsetof(lslam3_params_t, p_redetect), 0.0, 0.999},
    {"view-range", T_F32, offsetof(lslam3_params_t, view_range_m), 0.0, 1e6},
    {"view-az-deg", T_DEG, offsetof(lslam3_params_t, view_az_rad), 0.001, 360.0},
    {"view-el-deg", T_DEG, offsetof(lslam3_params_t, view_el_rad), 0.001, 180.0},
    {"view-yaw-deg", T_DEG, offsetof(lslam3_params_t, view_yaw_rad), -180.0, 180.0},
    {"view-pitch-deg", T_DEG, offsetof(lslam3_params_t, view_pitch_rad), -90.0, 90.0},
    {"view-margin", T_F32, offsetof(lslam3_params_t, view_margin_m), 0.0, 1e6},
};

const char *const tuning3_opt_names[] = {"active", "window", "max-updates", "sampled-assoc", "joint", "ess",
                                         "retire", "retire-chi2", "band-new", "band-sep", "revisit", "promote", "promote-scans",
                                         "delete-misses", "weigh-misses", "redetect", "view-range", "view-az-deg",
                                         "view-el-deg", "view-yaw-deg", "view-pitch-deg", "view-margin", NULL};

/* each option of the table that v has into its field of the struct at base, range-checked */
static int apply_table(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, const tune_opt_t *tab,
                       size_t count, void *base)
{
    const char *s;
    for (size_t i = 0; i < count; i++) {
        const tune_opt_t *t = &tab[i];
        if ((s = cli_get(v, spec, n, t->opt)) == NULL) continue;
        unsigned char *field = (unsigned char *)base + t->off;
        if (t->type == T_F32 || t->type == T_DEG) {
            double d;
            if (cli_f64(cmd, t->opt, s, t->lo, t->hi, &d) != 0) return -1;
            const float x = (float)(t->type == T_DEG ? d * M_PI / 180.0 : d);
            memcpy(field, &x, sizeof(x));
        } else {
            uint64_t u;
            if (cli_u64(cmd, t->opt, s, (uint64_t)t->lo, (uint64_t)t->hi, &u) != 0) return -1;
            if (t->type == T_U8) {
                const uint8_t x = (uint8_t)u;
                memcpy(field, &x, sizeof(x));
            } else {
                const uint16_t x = (uint16_t)u;
                memcpy(field, &x, sizeof(x));
            }
        }
    }
    return 0;
}

static int apply_thresholds(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, float *gate,
                            float *newc);

/* --band-sep only beside --band-new K > 0, as a file's band_new_sep_m only beside its
 * band_new_scans: a separation alone turns nothing on */
static int band_sep_alone(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, uint8_t scans)
{
    if (cli_get(v, spec, n, "band-sep") == NULL) return 0;
    if (cli_get(v, spec, n, "band-new") == NULL) {
        fprintf(stderr, "lslam %s: --band-sep is for the band's new landmarks: give --band-new K too (the shipped "
                        "dataset files say 5)\n", cmd);
        return -1;
    }
    if (scans == 0u) {
        fprintf(stderr, "lslam %s: --band-sep with --band-new 0: the band's new landmarks are off\n", cmd);
        return -1;
    }
    return 0;
}

int apply_tuning3(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, lslam3_params_t *p)
{
    if (apply_table(cmd, v, spec, n, k_tune3, sizeof(k_tune3) / sizeof(k_tune3[0]), p) != 0 ||
        band_sep_alone(cmd, v, spec, n, p->band_new_scans) != 0) {
        return -1;
    }
    return apply_thresholds(cmd, v, spec, n, &p->gate_chi2, &p->new_chi2);
}

const char *const sim_drive_opt_names[] = {"sigma-v", "sigma-steer-deg", "laps", "fov-deg", "laser-range",
                                           "odometry-per-scan", "clutter", "p-detect", "miss-persist", "outliers",
                                           "noise-corr-s", "stop-s", "odo-bias", NULL};

int sim_impair_opt(const char *name)
{
    return strcmp(name, "clutter") == 0 || strcmp(name, "p-detect") == 0 || strcmp(name, "miss-persist") == 0 ||
           strcmp(name, "outliers") == 0;
}

/* the impairments' options (both dimensions): clutter, p-detect, miss-persist, outliers 'P,K' */
static int apply_impair(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, double *clutter,
                        double *p_detect, double *miss_persist, double *outlier_p, double *outlier_k)
{
    const char *s;
    if ((s = cli_get(v, spec, n, "clutter")) != NULL && cli_f64(cmd, "clutter", s, 0.0, 50.0, clutter) != 0) return -1;
    if ((s = cli_get(v, spec, n, "p-detect")) != NULL && cli_f64(cmd, "p-detect", s, 0.01, 1.0, p_detect) != 0)
        return -1;
    if ((s = cli_get(v, spec, n, "miss-persist")) != NULL &&
        cli_f64(cmd, "miss-persist", s, 0.0, 0.99, miss_persist) != 0)
        return -1;
    double pk[2];
    size_t k = 0;
    if ((s = cli_get(v, spec, n, "outliers")) != NULL) {
        if (cli_f64_list(cmd, "outliers", s, 0.0, 1000.0, pk, 2, &k) != 0 || k != 2 || pk[0] > 1.0 ||
            (pk[0] > 0.0 && pk[1] < 1.0)) {
            fprintf(stderr, "lslam %s: --outliers: give 'P,K' with P in [0, 1] and K >= 1 (e.g. 0.03,6)\n", cmd);
            return -1;
        }
        *outlier_p = pk[0];
        *outlier_k = pk[1];
    }
    return 0;
}

int apply_sim3_drive(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, const char *sc,
                     sim3_impair_t *imp)
{
    memset(imp, 0, sizeof(*imp));
    for (size_t i = 0; sim_drive_opt_names[i] != NULL; i++) {
        if (!sim_impair_opt(sim_drive_opt_names[i]) && cli_get(v, spec, n, sim_drive_opt_names[i]) != NULL) {
            fprintf(stderr,
                    "lslam %s: --%s does not apply to the 3-D scenario %s (it takes --clutter, --p-detect, --miss-persist, "
                    "--outliers)\n",
                    cmd, sim_drive_opt_names[i], sc);
            return -1;
        }
    }
    return apply_impair(cmd, v, spec, n, &imp->clutter, &imp->p_detect, &imp->miss_persist, &imp->outlier_p,
                        &imp->outlier_k);
}

int apply_sim_drive(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, sim_config_t *c)
{
    const char *s;
    double d;
    uint64_t u;
    if ((s = cli_get(v, spec, n, "sigma-v")) != NULL) {
        if (cli_f64(cmd, "sigma-v", s, 0.0, 10.0, &d) != 0) return -1;
        c->sigma_v = d;
    }
    if ((s = cli_get(v, spec, n, "sigma-steer-deg")) != NULL) {
        if (cli_f64(cmd, "sigma-steer-deg", s, 0.0, 45.0, &d) != 0) return -1;
        c->sigma_steer = d * M_PI / 180.0;
    }
    if ((s = cli_get(v, spec, n, "laps")) != NULL) {
        if (cli_u64(cmd, "laps", s, 1, 1000, &u) != 0) return -1;
        c->laps = (int)u;
    }
    if ((s = cli_get(v, spec, n, "fov-deg")) != NULL) {
        if (cli_f64(cmd, "fov-deg", s, 1.0, 360.0, &d) != 0) return -1;
        c->fov = d * M_PI / 180.0;
    }
    if ((s = cli_get(v, spec, n, "laser-range")) != NULL) {
        if (cli_f64(cmd, "laser-range", s, 1.0, 1000.0, &d) != 0) return -1;
        c->max_range = d;
    }
    if ((s = cli_get(v, spec, n, "odometry-per-scan")) != NULL) {
        if (cli_u64(cmd, "odometry-per-scan", s, 1, 1000, &u) != 0) return -1;
        c->obs_every = (int)u;
    }
    if (apply_impair(cmd, v, spec, n, &c->clutter, &c->p_detect, &c->miss_persist, &c->outlier_p, &c->outlier_k) != 0)
        return -1;
    if ((s = cli_get(v, spec, n, "noise-corr-s")) != NULL && cli_f64(cmd, "noise-corr-s", s, 0.0, 3600.0, &c->corr_s) != 0)
        return -1;
    if ((s = cli_get(v, spec, n, "stop-s")) != NULL && cli_f64(cmd, "stop-s", s, 0.0, 3600.0, &c->stop_s) != 0) return -1;
    double pk[2];
    size_t k = 0;
    if ((s = cli_get(v, spec, n, "odo-bias")) != NULL) {
        if (cli_f64_list(cmd, "odo-bias", s, -10.0, 10.0, pk, 2, &k) != 0 || k != 2) {
            fprintf(stderr, "lslam %s: --odo-bias: give 'V,U' (m/s, and deg/s or deg of steering)\n", cmd);
            return -1;
        }
        c->bias_v = pk[0];
        c->bias_u1 = pk[1] * M_PI / 180.0;
    }
    return 0;
}

/* the association thresholds of either dimension, --gate and --new: they depend on each other,
 * the gate raises the new-landmark threshold, --new below the gate is refused */
static int apply_thresholds(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, float *gate,
                            float *newc)
{
    const char *s;
    double d;
    if ((s = cli_get(v, spec, n, "gate")) != NULL) {
        if (cli_f64(cmd, "gate", s, 0.01, 1e6, &d) != 0) return -1;
        *gate = (float)d;
        if (*newc < *gate) *newc = *gate;
    }
    if ((s = cli_get(v, spec, n, "new")) != NULL) {
        if (cli_f64(cmd, "new", s, 0.01, 1e6, &d) != 0) return -1;
        if ((float)d < *gate) {
            fprintf(stderr, "lslam %s: --new must be >= the gate (%g)\n", cmd, (double)*gate);
            return -1;
        }
        *newc = (float)d;
    }
    return 0;
}

int apply_tuning(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, lslam_params_t *p)
{
    if (cli_get(v, spec, n, "revisit") != NULL) {
        fprintf(stderr, "lslam %s: --revisit does not apply to the planar filters (the 6-DoF filters' revisit registration)\n", cmd);
        return -1;
    }
    static const char *const view3[] = {"view-range", "view-az-deg", "view-el-deg", "view-yaw-deg", "view-pitch-deg",
                                        "view-margin"};
    for (size_t i = 0; i < sizeof(view3) / sizeof(view3[0]); i++) {
        if (cli_get(v, spec, n, view3[i]) != NULL) {
            fprintf(stderr, "lslam %s: --%s does not apply to the planar filters (the 6-DoF sensor's view; planar: "
                            "the log's max_range_m and fov_deg, or --max-range)\n", cmd, view3[i]);
            return -1;
        }
    }
    if (apply_table(cmd, v, spec, n, k_tune, sizeof(k_tune) / sizeof(k_tune[0]), p) != 0 ||
        band_sep_alone(cmd, v, spec, n, p->band_new_scans) != 0) {
        return -1;
    }
    if (apply_thresholds(cmd, v, spec, n, &p->gate_chi2, &p->new_chi2) != 0) return -1;
    if (cli_has(v, spec, n, "known-assoc")) {
        p->known_association = 1u;
    }
    return 0;
}

int load_dataset(const char *cmd, const char *name, const cli_vals_t *v, const cli_opt_t *spec, size_t n,
                 drive_log_t *g, dataset_info_t *info)
{
    dataset_opts_t o;
    memset(&o, 0, sizeof(o));
    o.root = cli_get(v, spec, n, "data");
    o.laser = cli_get(v, spec, n, "laser");
    const char *s = cli_get(v, spec, n, "detections");
    if (s != NULL) {
        if (strcmp(s, "auto") == 0) o.source = DETECT_AUTO;
        else if (strcmp(s, "reference") == 0) o.source = DETECT_REFERENCE;
        else if (strcmp(s, "raw") == 0) o.source = DETECT_RAW;
        else {
            fprintf(stderr, "lslam %s: --detections: '%s' is not auto, reference or raw\n", cmd, s);
            return -2;
        }
    }
    if ((s = cli_get(v, spec, n, "duration")) != NULL && cli_f64(cmd, "duration", s, 1.0, 1e6, &o.duration_s) != 0)
        return -2;
    if ((s = cli_get(v, spec, n, "max-range")) != NULL && cli_f64(cmd, "max-range", s, 1.0, 1000.0, &o.max_range_m) != 0)
        return -2;
    if ((s = cli_get(v, spec, n, "steer-cal")) != NULL) {
        double cal[2];
        size_t nc = 0;
        if (cli_f64_list(cmd, "steer-cal", s, -1e6, 1e6, cal, 2, &nc) != 0 || nc != 2 || !(cal[0] > 0.5 && cal[0] < 2.0) ||
            !(fabs(cal[1]) < 0.2)) {
            fprintf(stderr, "lslam %s: --steer-cal: expected SCALE,OFFSET with 0.5 < SCALE < 2, |OFFSET| < 0.2 rad\n", cmd);
            return -2;
        }
        o.steer_cal = 2;
        o.steer_scale = cal[0];
        o.steer_offset_rad = cal[1];
    }
    char err[1024];
    if (dataset_load(name, &o, g, info, err, sizeof(err)) != 0) {
        fprintf(stderr, "lslam %s: %s\n", cmd, err);
        return -1;
    }
    double d;
    const struct {
        const char *opt;
        double *dst;
        double scale, lo, hi;
    } noise[] = {{"noise-v", &g->meta.sigma_v, 1.0, 1e-3, 10.0},
                 {"noise-steer-deg", &g->meta.sigma_steer, M_PI / 180.0, 1e-3, 45.0},
                 {"noise-range", &g->meta.sigma_range, 1.0, 1e-3, 10.0},
                 {"noise-bearing-deg", &g->meta.sigma_bearing, M_PI / 180.0, 1e-3, 45.0}};
    for (size_t i = 0; i < sizeof(noise) / sizeof(noise[0]); i++) {
        if ((s = cli_get(v, spec, n, noise[i].opt)) != NULL) {
            if (cli_f64(cmd, noise[i].opt, s, noise[i].lo, noise[i].hi, &d) != 0) {
                log_free(g);
                return -2;
            }
            *noise[i].dst = d * noise[i].scale;
        }
    }
    return 0;
}

void print_dataset_info(FILE *fp, const char *name, const dataset_info_t *i)
{
    fprintf(fp, "dataset %s: %.1f s, %zu odometry samples, %zu scans (%zu through the core detector: %zu features; "
                "%zu with reference detections: %zu; %zu over the per-scan capacity dropped), %zu GPS fixes (%zu outside the run, %zu dropped as outliers); "
                "start pose fitted to %zu GPS fixes, rms %.2f m\n", name, i->duration_s, i->controls, i->scans,
            i->scans_raw, i->features_raw, i->scans_reference, i->features_reference, i->features_dropped, i->gps_fixes, i->gps_outside,
            i->gps_dropped,
            i->start_fit_fixes, i->start_fit_m);
}

int plot_run(const char *file, const char *title, const drive_log_t *g, const run_result_t *r)
{
    double (*dr)[3] = NULL;
    size_t n_dr = 0;
    (void)run_dead_reckoning(g, &dr, &n_dr);
    double *tl = malloc((g->n_lm + 1) * 2 * sizeof(double));
    if (tl == NULL) {
        free(dr);
        return -1;
    }
    for (size_t i = 0; i < g->n_lm; i++) {
        tl[2 * i] = g->lm[i].x;
        tl[2 * i + 1] = g->lm[i].y;
    }
    double *gp = malloc((g->n_gps + 1) * 2 * sizeof(double));
    if (gp == NULL) {
        free(dr);
        free(tl);
        return -1;
    }
    size_t ng = 0;
    for (size_t i = 0; i < g->n_gps; i++) {
        if (!g->gps[i].valid) continue;
        gp[2 * ng] = g->gps[i].x;
        gp[2 * ng + 1] = g->gps[i].y;
        ng++;
    }
    svg_layer_t L[7];
    size_t n = 0;
    if (ng) L[n++] = (svg_layer_t){gp, ng, 2, SVG_DOTS, "#2ca02c", "GPS (valid fixes)"};
    if (g->n_lm) L[n++] = (svg_layer_t){tl, g->n_lm, 2, SVG_CROSS, "#000", g->n_gps ? "surveyed beacons" : "true landmarks"};
    L[n++] = (svg_layer_t){&r->map[0][0], r->n_map, 2, SVG_DOTS, "#d62728", "estimated landmarks (best particle)"};
    if (g->n_lm && !g->n_gps) L[n++] = (svg_layer_t){&r->tru[0][0], r->n_traj, 3, SVG_LINE, "#000", "true path"};
    L[n++] = (svg_layer_t){&dr[0][0], n_dr, 3, SVG_DASH, "#999", "dead reckoning"};
    L[n++] = (svg_layer_t){&r->est[0][0], r->n_traj, 3, SVG_LINE, "#1f77b4", "estimate (weighted mean)"};
    if (r->bt_path != NULL && r->n_bt > 0)
        L[n++] = (svg_layer_t){&r->bt_path[0][0], r->n_bt, 3, SVG_LINE, "#ff7f0e", "batch reference (--smooth)"};
    const int rc = svg_plot(file, title, L, n);
    free(gp);
    free(tl);
    free(dr);
    return rc;
}

static stats_times_t step_times(const run_result_t *r)
{
    double *t = malloc((r->steps + 1) * sizeof(double));
    stats_times_t s = {NAN, NAN, NAN};
    if (t == NULL) {
        return s;
    }
    memcpy(t, r->step_ms, r->steps * sizeof(double));
    s = stats_times(t, r->steps);
    free(t);
    return s;
}

void print_run_summary(FILE *fp, const char *filter, unsigned particles, const run_result_t *r, double dr_err)
{
    const stats_times_t t = step_times(r);
    fprintf(fp, "filter %s, %u particles, %zu scans, %zu landmarks in the best map\n", filter, particles, r->steps,
            r->landmarks);
    if (r->has_gps) {
        fprintf(fp, "  position error against GPS (%zu fixes): aligned mean %.3f m (median %.3f, 90 %% %.3f, max "
                    "%.3f m); not aligned mean %.3f m, max %.3f m, final %.3f m (dead reckoning aligned mean %.3f m)\n",
                r->gps_used, r->pos_err_mean, r->pos_err_median, r->pos_err_p90, r->pos_err_max, r->pos_err_raw_mean,
                r->pos_err_raw_max, r->pos_err_raw_final, dr_err);
        if (r->map_total)
            fprintf(fp, "  map error against %zu surveyed landmarks (after the path's alignment): mean %.3f m, "
                        "%zu matched within 3 m\n", r->map_total, r->map_err_mean, r->map_matched);
    } else {
        if (!r->has_truth)
            fprintf(fp, "  position error: not measured - the log has no ground truth (no truth.txt beside it, no GPS)\n");
        else
            fprintf(fp, "  position error: mean %.3f m, max %.3f m, final %.3f m (dead reckoning mean %.3f m)\n"
                        "  heading error: mean %.2f deg, max %.2f deg; position error with the path aligned to the "
                        "truth: mean %.3f m\n",
                    r->pos_err_mean, r->pos_err_max, r->pos_err_final, dr_err, r->heading_err_mean_deg,
                    r->heading_err_max_deg, r->pos_err_aligned_mean);
        if (r->feat_matched + r->feat_missing > 0)
            fprintf(fp, "  feature error: mean %.3f m over %zu observed landmarks (%zu not mapped within 5 m)%s",
                    r->feat_err_mean, r->feat_matched, r->feat_missing,
                    isfinite(r->feat_err_aligned_mean) ? "; with the path's alignment to the truth applied to the map: "
                                                       : "\n");
        if (r->feat_matched + r->feat_missing > 0 && isfinite(r->feat_err_aligned_mean))
            fprintf(fp, "%.3f m\n", r->feat_err_aligned_mean);
        if (r->true_landmarks > 0 && isfinite(r->assoc.right))
            eval_assoc_print(fp, r->landmarks, r->true_landmarks, r->ospa_m, &r->assoc);
    }
    if (r->repeated > 0)
        fprintf(fp, "  input: %zu repeated records (the same sample again) skipped\n", r->repeated);
    if (r->smooth_err[0] != '\0')
        fprintf(fp, "  smoothing failed: %s (the online results above stand)\n", r->smooth_err);
    if (r->smoothed)
        fprintf(fp, "  smoothed lineage of the best particle (%zu nodes, %zu observations, %zu landmarks, %.3f s): "
                    "mean error %.3f m%s%.3f m not aligned; the lineage's own filtered positions %.3f m\n",
                r->sm_nodes, r->sm_obs, r->sm_landmarks, r->sm_solve_s, r->sm_err_mean,
                r->has_gps ? " aligned, " : ", ", r->sm_err_raw_mean, r->lin_err_mean);
    if (r->smoothed) {
        fprintf(fp, "  batch (nonlinear, same association; %d iterations, %zu observations down-weighted, %.3f s): "
                    "mean error %.3f m%s%.3f m not aligned\n", r->bt_iterations, r->bt_downweighted, r->bt_s,
                r->bt_err_mean, r->has_gps ? " aligned, " : ", ", r->bt_err_raw_mean);
        if (r->has_gps)
            fprintf(fp, "  batch per GPS fix, aligned: median %.3f m, 90 %% %.3f m\n", r->bt_err_median,
                    r->bt_err_p90);
        if (r->has_gps && r->sm_gaps > 0)
            fprintf(fp, "  the smoothed figures use %zu GPS fixes; %zu fixes fell in the %zu gaps of more than %.0f s "
                        "between the smoother's nodes (scans with observations) and are left out: the path is not "
                        "interpolated across a gap\n", r->sm_gps_used, r->sm_gps_left_out, r->sm_gaps,
                    (double)EVAL_MAX_GAP_US * 1e-6);
    }
    if (r->has_gps || !r->has_truth)
        fprintf(fp, "  resampled on %.1f %% of scans\n", r->resample_pct);
    else
        fprintf(fp, "  resampled on %.1f %% of scans; robot position NEES mean %.2f, median %.2f (2 expected)\n",
                r->resample_pct, r->nees_mean, r->nees_median);
    fprintf(fp, "  time per scan step: median %.4f ms, p99 %.4f ms, max %.4f ms; total %.3f s\n", t.median, t.p99,
            t.max, r->total_s);
    const lslam_counters_t *c = &r->cnt;
    fprintf(fp, "  counters: matched %u, new %u, ignored %u, conflicts %u, pool_full %u, dense_full %u, "
                "frozen %u, reentered %u, promoted %u, deleted %u, evicted %u, numeric_faults %u, psd_repairs %u\n",
            c->matched, c->new_landmarks, c->ignored, c->conflicts, c->pool_full, c->dense_full, c->frozen,
            c->reentered, c->promoted, c->deleted, c->evicted, c->numeric_faults, c->psd_repairs);
    if (c->retired)
        fprintf(fp, "  retirement: %u confirmed landmarks deleted as contradicted\n", c->retired);
    if (r->band_new_scans != 0u)
        fprintf(fp, "  the band's new landmarks (fresh within %u scans, %g m apart): %u started\n",
                (unsigned)r->band_new_scans, (double)r->band_new_sep_m, c->band_started);
    if (r->p_detect > 0.0f)
        fprintf(fp, "  misses in the weights: p_detect %g, after a miss %g\n", (double)r->p_detect,
                (double)(r->p_redetect > 0.0f ? r->p_redetect : r->p_detect));
    if (c->capped)
        fprintf(fp, "  max_updates: %u matched observations left out of the updates\n", c->capped);
    if (c->joint_runs)
        fprintf(fp, "  joint compatibility: %u searches, %u observations left without their candidates, %u cut short\n",
                c->joint_runs, c->joint_unpaired, c->joint_cut);
    if (c->rejected_inputs || c->time_gaps || c->weight_resets)
        fprintf(fp, "  input: %u samples refused (%u beyond a physical limit), %u gaps in time, %u weight resets\n",
                c->rejected_inputs, c->out_of_limits, c->time_gaps, c->weight_resets);
}

void json_run(FILE *fp, const char *filter, unsigned particles, const run_result_t *r, double dr_err)
{
    const stats_times_t t = step_times(r);
    /* real logs: over the GPS fixes; logs with truth: over the steps with a true pose (only);
     * a replay has neither (null) */
    const double sd = r->has_gps || r->has_truth ? r->pos_err_std : NAN;
    fprintf(fp, "{\"filter\": \"%s\", \"particles\": %u, \"time_per_step_ms\": {\"median\": ", filter, particles);
    json_num(fp, t.median);
    json_field(fp, "p99", t.p99);
    json_field(fp, "max", t.max);
    fprintf(fp, "}, \"position_error_m\": {\"mean\": ");
    json_num(fp, r->pos_err_mean);
    json_field(fp, "std", sd);
    json_field(fp, "max", r->pos_err_max);
    json_field(fp, "final", r->pos_err_final);
    if (r->has_gps) {
        json_field(fp, "median", r->pos_err_median);
        json_field(fp, "p90", r->pos_err_p90);
        fprintf(fp, ", \"gps_fixes\": %zu}, \"position_error_raw_m\": {\"mean\": ", r->gps_used);
        json_num(fp, r->pos_err_raw_mean);
        json_field(fp, "max", r->pos_err_raw_max);
        json_field(fp, "final", r->pos_err_raw_final);
        json_field(fp, "settled_after_s", r->pos_err_raw_settled_s);
        if (r->map_total) {
            fprintf(fp, "}, \"map_error_m\": {\"mean\": ");
            json_num(fp, r->map_err_mean);
            fprintf(fp, ", \"matched\": %zu, \"surveyed\": %zu", r->map_matched, r->map_total);
        }
    }
    if (!r->has_gps) {
        fprintf(fp, "}, \"position_error_aligned_m\": {\"mean\": ");
        json_num(fp, r->has_truth ? r->pos_err_aligned_mean : NAN);
        fprintf(fp, "}, \"heading_error_deg\": {\"mean\": ");
        json_num(fp, r->has_truth ? r->heading_err_mean_deg : NAN);
        json_field(fp, "max", r->has_truth ? r->heading_err_max_deg : NAN);
    }
    fprintf(fp, "}, \"feature_error_m\": {\"mean\": ");
    json_num(fp, r->feat_err_mean);
    json_field(fp, "aligned", r->feat_err_aligned_mean);
    fprintf(fp, "}, \"true_landmarks\": %zu, \"repeated_records\": %zu, \"map_ospa_m\": ", r->true_landmarks,
            r->repeated);
    json_num(fp, r->ospa_m);
    json_assoc(fp, &r->assoc);
    fprintf(fp, ", \"resample_pct\": ");
    json_num(fp, r->resample_pct);
    json_field(fp, "nees_position", r->nees_mean);
    json_field(fp, "nees_position_median", r->nees_median);
    fprintf(fp, ", \"dead_reckoning_error_m\": {\"mean\": ");
    json_num(fp, dr_err);
    fprintf(fp, "}, \"total_time_s\": ");
    json_num(fp, r->total_s);
    if (r->smoothed) {
        fprintf(fp, ", \"smoothed\": {\"position_error_m\": {\"mean\": ");
        json_num(fp, r->sm_err_mean);
        json_field(fp, "max", r->sm_err_max);
        fprintf(fp, "}, \"position_error_raw_m\": {\"mean\": ");
        json_num(fp, r->sm_err_raw_mean);
        fprintf(fp, "}, \"lineage_position_error_m\": {\"mean\": ");
        json_num(fp, r->lin_err_mean);
        fprintf(fp, "}, \"batch_position_error_m\": {\"mean\": ");
        json_num(fp, r->bt_err_mean);
        if (r->has_gps) {
            json_field(fp, "median", r->bt_err_median);
            json_field(fp, "p90", r->bt_err_p90);
        }
        fprintf(fp, "}, \"batch_position_error_raw_m\": {\"mean\": ");
        json_num(fp, r->bt_err_raw_mean);
        fprintf(fp, "}, \"nodes\": %zu, \"observations\": %zu, \"landmarks\": %zu, \"gaps\": %zu, \"gps_fixes\": %zu, "
                    "\"gps_fixes_in_gaps\": %zu, \"solve_s\": ", r->sm_nodes, r->sm_obs, r->sm_landmarks, r->sm_gaps,
                r->sm_gps_used, r->sm_gps_left_out);
        json_num(fp, r->sm_solve_s);
        fprintf(fp, "}");
    }
    fprintf(fp, ", \"steps\": %zu, \"landmarks\": %zu, \"counters\": {\"matched\": %u, \"new_landmarks\": %u, "
                "\"ignored\": %u, \"conflicts\": %u, \"pool_full\": %u, \"dense_full\": %u, \"frozen\": %u, "
                "\"reentered\": %u, \"deleted\": %u, \"numeric_faults\": %u, \"psd_repairs\": %u, "
                "\"resamples\": %u, \"promoted\": %u, \"evicted\": %u, \"capped\": %u, \"joint_runs\": %u, "
                "\"joint_unpaired\": %u, \"joint_cut\": %u, \"retired\": %u, \"band_started\": %u}, \"band_new_scans\": %u, "
                "\"band_new_sep_m\": %g, \"p_detect\": %g, \"p_redetect\": %g}",
            r->steps, r->landmarks, r->cnt.matched, r->cnt.new_landmarks, r->cnt.ignored, r->cnt.conflicts,
            r->cnt.pool_full, r->cnt.dense_full, r->cnt.frozen, r->cnt.reentered, r->cnt.deleted,
            r->cnt.numeric_faults, r->cnt.psd_repairs, r->cnt.resamples, r->cnt.promoted, r->cnt.evicted,
            r->cnt.capped, r->cnt.joint_runs, r->cnt.joint_unpaired, r->cnt.joint_cut, r->cnt.retired,
            r->cnt.band_started, (unsigned)r->band_new_scans, (double)r->band_new_sep_m, (double)r->p_detect, (double)r->p_redetect);
}


uint32_t exact_lost(lslam_filter_kind_t kind, uint32_t pool_full, uint32_t dense_full)
{
    return kind == LSLAM_FILTER_LSLAM_EXACT ? pool_full + dense_full : 0u;
}

int exact_refuse(const char *cmd, int dof, const char *what, uint32_t lost, size_t bad_runs, size_t runs)
{
    char in[96] = "";
    if (runs > 1u) snprintf(in, sizeof(in), " in %zu of the %zu runs (up to %u landmarks in one)", bad_runs, runs,
                            (unsigned)lost);
    else snprintf(in, sizeof(in), ": %u landmarks", (unsigned)lost);
    fprintf(stderr,
            "lslam %s: lslam-exact is not exact on %s%s found no room in its %d dense slots (%s of this build), "
            "so its figures are a bounded filter's; run it from 'make exact' (build/exact/bin/lslam, room for %d), "
            "or run lslam, the bounded variant\n",
            cmd, what, in, dof == 6 ? LSLAM3_MAX_ACTIVE : LSLAM_MAX_ACTIVE,
            dof == 6 ? "LSLAM3_MAX_ACTIVE" : "LSLAM_MAX_ACTIVE", dof == 6 ? 256 : 384);
    return 1;
}
