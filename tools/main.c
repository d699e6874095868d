/* lslam: the host tool. Subcommands sim, run, bench, demo, sizes, detect, convert, replay, live (each
 * has --help). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "common.h"
#include "conf.h"
#include "trace.h"
#include "live.h"
#include "mapfile.h"
#include "replay.h"
#include "replay3.h"
#include "log3.h"
#include "sim3.h"
#include "starry.h"
#include "svg.h"

#include "lslam/detect.h"
#include "lslam/filter3.h"
#include "lslam/runner.h"
#include "lslam/runner3.h"

#define NOPT(a) (sizeof(a) / sizeof((a)[0]))

/* ---- sim ------------------------------------------------------------------------------ */
static const cli_opt_t k_sim_opts[] = {
    {"scenario", 1, "planar-paper (default), planar-webmap, planar-diffdrive or planar-indoor (robots reporting (v, omega)); "
                    "6-DoF: 3d-noloop, 3d-loop32, 3d-loop64 (the 3-D log format)"},
    {"seed", 1, "noise seed (default 1)"},
    {"out", 1, "output directory (required)"},
    {"map", 1, "Octave text map ('lm'/'wp' blocks) replacing the scenario's map"},
    {"data", 1, "data root holding sim_maps/ for planar-webmap (default $LSLAM_DATA, else data/)"},
    SIM_DRIVE_OPTS,
};

static int make_config(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, sim_config_t *c)
{
    const char *sc = cli_get(v, spec, n, "scenario");
    char err[512];
    if (sim_scenario(sc ? sc : "planar-paper", cli_get(v, spec, n, "map"), cli_get(v, spec, n, "data"), c, err,
                     sizeof(err)) != 0) {
        fprintf(stderr, "lslam %s: %s\n", cmd, err);
        return -1;
    }
    return apply_sim_drive(cmd, v, spec, n, c);
}

static int cmd_sim(int argc, char **argv)
{
    cli_vals_t v;
    const int rc = cli_parse(argc, argv, "sim", "--out DIR [options]", k_sim_opts, NOPT(k_sim_opts), &v);
    if (rc != 0) return rc > 0 ? 0 : 2;
    const char *out = cli_get(&v, k_sim_opts, NOPT(k_sim_opts), "out");
    if (out == NULL || v.n_pos != 0) {
        fprintf(stderr, "lslam sim: --out DIR is required and no other argument is taken\n");
        return 2;
    }
    uint64_t seed = 1;
    const char *s = cli_get(&v, k_sim_opts, NOPT(k_sim_opts), "seed");
    if (s && cli_u64("sim", "seed", s, 0, UINT64_MAX, &seed) != 0) return 2;
    const char *sc3 = cli_get(&v, k_sim_opts, NOPT(k_sim_opts), "scenario");
    if (sim3_is(sc3)) {
        if (cli_get(&v, k_sim_opts, NOPT(k_sim_opts), "map") != NULL) {
            fprintf(stderr, "lslam sim: --map does not apply to the 3-D scenario %s\n", sc3);
            return 2;
        }
        sim3_impair_t imp;
        if (apply_sim3_drive("sim", &v, k_sim_opts, NOPT(k_sim_opts), sc3, &imp) != 0) return 2;
        drive3_t d;
        sim3_config_t cfg;
        sim3_info_t info;
        char err[256];
        if (sim3_make_impaired(sc3, seed, &imp, &d, &cfg, &info, err, sizeof(err)) != 0) {
            fprintf(stderr, "lslam sim: %s\n", err);
            return 1;
        }
        log3_meta_t m;
        memset(&m, 0, sizeof(m));
        snprintf(m.scenario, sizeof(m.scenario), "%s", sc3);
        m.seed = seed;
        m.sigma_v[0] = (float)cfg.sigma_v_mps;
        m.sigma_w[0] = m.sigma_w[1] = (float)cfg.sigma_w_rps;
        m.sigma_range = (float)cfg.sigma_range_m;
        m.sigma_az = (float)cfg.sigma_az_rad;
        m.sigma_el = (float)cfg.sigma_el_rad;
        m.max_range = (float)cfg.range_m;
        m.view_az = m.view_el = (float)(2.0 * cfg.half_fov_rad);
        if (imp.clutter > 0.0 || (imp.p_detect > 0.0 && imp.p_detect < 1.0) || imp.outlier_p > 0.0) {
            const int w = snprintf(m.impairments, sizeof(m.impairments), "clutter %g p_detect %g outliers %g,%g",
                                   imp.clutter, imp.p_detect, imp.outlier_p, imp.outlier_k);
            if (imp.miss_persist > 0.0 && w > 0 && (size_t)w < sizeof(m.impairments))
                snprintf(m.impairments + w, sizeof(m.impairments) - (size_t)w, " miss_persist %g", imp.miss_persist);
        }
        const int wrc = log3_write_dir(&d, &m, out);
        if (wrc == 0) {
            printf("wrote %s/log.txt (6-DoF): scenario %s, seed %llu, %zu steps, %.1f m, %zu observations of %zu "
                   "landmarks, %.1f s\n", out, sc3, (unsigned long long)seed, d.n, info.path_m, d.n_obs, info.observed,
                   (double)d.t_us[d.n - 1] * 1e-6);
            if (info.missed + info.clutter + info.outliers > 0u) {
                printf("impairments: %zu detections missed, %zu false detections (%zu beyond a scan's %d dropped), %zu "
                       "outliers\n", info.missed, info.clutter, info.clutter_dropped, LSLAM3_MAX_OBS, info.outliers);
            }
        }
        drive3_free(&d);
        return wrc == 0 ? 0 : 1;
    }
    sim_config_t c;
    if (make_config("sim", &v, k_sim_opts, NOPT(k_sim_opts), &c) != 0) {
        sim_config_free(&c);
        return 2;
    }
    drive_log_t g;
    if (sim_run(&c, seed, &g) != 0 || log_write_dir(&g, out) != 0) {
        sim_config_free(&c);
        return 1;
    }
    size_t scans = 0;
    size_t obs = g.n_obs;
    for (size_t i = 0; i < g.n_ev; i++) scans += g.ev[i].kind == 'O';
    printf("wrote %s/log.txt: scenario %s, seed %llu, %zu events, %zu scans, %.1f observations per scan, "
           "%zu landmarks, %.1f s\n", out, c.name, (unsigned long long)seed, g.n_ev, scans,
           scans ? (double)obs / (double)scans : 0.0, c.n_lm, g.n_ev ? (double)g.ev[g.n_ev - 1].t_us * 1e-6 : 0.0);
    log_free(&g);
    sim_config_free(&c);
    return 0;
}

/* ---- run ------------------------------------------------------------------------------ */
static const cli_opt_t k_run_opts[] = {
    {"filter", 1, "lslam (default), lslam-exact, lslam-paper, fastslam1, fastslam2"},
    {"particles", 1, "number of particles (default 20)"},
    {"seed", 1, "filter seed (default 1)"},
    {"json", 1, "write the result object to this file"},
    {"trajectory", 1, "write the estimate in TUM format (t x y z qx qy qz qw)"},
    {"trace", 1, "write the particle set after each scan: t, observations, matched, new, ignored, ESS before resampling, resampled, survivors, heading (6-DoF: rotation) spread [deg], NEES"},
    {"plot", 1, "write a picture of the map and path (SVG)"},
    {"landmarks", 1, "write the best particle's map at the end: one 'x y' line per landmark"},
    KEEP_OPTS,
    KEEP_RUN_OPTS,
    {"heading-oracle", 0, "give the filter the true heading (6-DoF: rotation) (tests of the linear part)"},
    {"dataset", 1, "run on a real dataset instead of a LOG: victoria-park, car-park, starry-night (6-DoF)"},
    {"scenario", 1, "run a 3-D scenario simulated in memory instead of a LOG: 3d-noloop, 3d-loop32, 3d-loop64"},
    {"sim-seed", 1, "the 3-D scenario's noise seed (default 1)"},
    {"smoothed-trajectory", 1, "write the smoothed path in TUM format (implies --smooth)"},
    {"batch-trajectory", 1, "write the batch reference path in TUM format (implies --smooth)"},
    SMOOTH_OPTS,
    DATASET_OPTS,
    FILTER_TUNING_OPTS,
};

/* the 6-DoF run's pictures: the path (truth, estimate) and the map (true landmarks, the heaviest
 * particle's) projected on the x-y plane (FILE) and the x-z plane (FILE with "-xz" before its
 * extension) */
static int plot3(const char *file, const char *what, const char *filter, const drive3_t *d, const drive3_trace_t *tr,
                 const drive3_result_t *r)
{
    char side[4200];
    const char *dot = strrchr(file, '.');
    const size_t stem = dot != NULL && strchr(dot, '/') == NULL ? (size_t)(dot - file) : strlen(file);
    snprintf(side, sizeof(side), "%.*s-xz%s", (int)stem, file, dot != NULL && strchr(dot, '/') == NULL ? dot : ".svg");
    const size_t n = d->n, nl = d->n_lm, nm = tr->n_map;
    double *buf = calloc(2 * (2 * n + nl + nm) + 8, sizeof(double));
    if (buf == NULL) return -1;
    int rc = 0;
    for (int plane = 0; plane < 2 && rc == 0; plane++) {
        const int c = plane == 0 ? 1 : 2; /* the second coordinate: y, then z */
        double *tp = buf, *ep = buf + 2 * n, *lp = buf + 4 * n, *mp = buf + 4 * n + 2 * nl;
        for (size_t k = 0; k < n; k++) {
            if (d->has_truth) {
                tp[2 * k] = d->p[k][0];
                tp[2 * k + 1] = d->p[k][c];
            }
            ep[2 * k] = tr->est[k][0];
            ep[2 * k + 1] = tr->est[k][c];
        }
        for (size_t j = 0; j < nl && d->has_truth; j++) {
            lp[2 * j] = d->lm[j][0];
            lp[2 * j + 1] = d->lm[j][c];
        }
        for (size_t j = 0; j < nm; j++) {
            mp[2 * j] = tr->map[j][0];
            mp[2 * j + 1] = tr->map[j][c];
        }
        const svg_layer_t layers[] = {
            {lp, d->has_truth ? nl : 0, 2, SVG_DOTS, "#999999", "true landmarks"},
            {tp, d->has_truth ? n : 0, 2, SVG_LINE, "#333333", "true path"},
            {mp, nm, 2, SVG_CROSS, "#d62728", "map (heaviest particle)"},
            {ep, n, 2, SVG_LINE, "#1f77b4", "estimate"},
        };
        char title[640];
        char figs[160] = "no truth: error not measured";
        if (d->has_truth)
            snprintf(figs, sizeof(figs), "mean error %.2f m, %.1f deg (dead reckoning %.2f m, %.1f deg)", r->pos_err_mean,
                     r->rot_err_mean_deg, r->dr_pos_err_mean, r->dr_rot_err_mean_deg);
        snprintf(title, sizeof(title), "%s, %s view: %s (6-DoF), %u particles, %s", what,
                 plane == 0 ? "top (x-y)" : "side (x-z)", filter, (unsigned)tr->particles, figs);
        rc = svg_plot_axes(plane == 0 ? file : side, title, "x [m]", plane == 0 ? "y [m]" : "z [m]", layers,
                           sizeof(layers) / sizeof(layers[0]));
    }
    free(buf);
    if (rc == 0) printf("  pictures: %s (x-y), %s (x-z)\n", file, side);
    return rc;
}

/* lslam run --dataset starry-night | --scenario 3d-*: the 6-DoF L-SLAM (bounded or exact) on the stereo +
 * IMU drive against Vicon, or on a simulated 3-D drive against its truth; dead reckoning beside it */
/* a JSON number at 6 decimals (as the rest of the 6-DoF run's file), null when missing; with
 * key: ', "key": v' */
static void j6(FILE *fp, const char *key, double v)
{
    if (key != NULL) fprintf(fp, ", \"%s\": ", key);
    if (isfinite(v)) fprintf(fp, "%.6f", v);
    else fputs("null", fp);
}

static int run_3d(const cli_vals_t *v, const cli_opt_t *spec, size_t n, const char *scenario, const char *logdir)
{
    /* a log's name in the pictures' titles, not its whole path */
    const char *what = logdir != NULL ? logdir : scenario != NULL ? scenario : "starry-night";
    char logname[256];
    if (logdir != NULL) {
        size_t k = strlen(logdir);
        while (k > 1 && logdir[k - 1] == '/') k--;
        size_t b = k;
        while (b > 0 && logdir[b - 1] != '/') b--;
        snprintf(logname, sizeof(logname), "log %.*s", (int)(k - b), logdir + b);
    }
    if (drive3_check_options("run", what, v, spec, n) != 0) return 2;
    const char *fname = drive3_filter_name(v, spec, n);
    const char *s;
    if ((scenario == NULL || logdir != NULL) && cli_get(v, spec, n, "sim-seed") != NULL) {
        fprintf(stderr, "lslam run: --sim-seed applies to a simulated scenario only\n");
        return 2;
    }
    uint64_t seed = 1, sim_seed = 1;
    if ((s = cli_get(v, spec, n, "sim-seed")) && cli_u64("run", "sim-seed", s, 0, UINT64_MAX, &sim_seed)) return 2;
    char err[1024];
    starry_t sn;
    drive3_t sim;
    const drive3_t *d = NULL;
    lslam3_params_t prm;
    memset(&sn, 0, sizeof(sn));
    memset(&sim, 0, sizeof(sim));
    log3_meta_t lm3;
    if (logdir != NULL) {
        if (log3_read_dir(&sim, &lm3, logdir, err, sizeof(err)) != 0) {
            fprintf(stderr, "lslam run: %s\n", err);
            return 1;
        }
        d = &sim;
        log3_params(d, &lm3, &prm);
        printf("6-DoF log %s (scenario %s, seed %llu): %zu steps, %zu observations%s\n", logdir, lm3.scenario,
               (unsigned long long)lm3.seed, d->n, d->n_obs, d->has_truth ? ", with truth" : ", no truth");
    } else if (scenario == NULL) {
        const char *root = cli_get(v, spec, n, "data");
        if (starry_read(root ? root : conf_data_root(), &sn, err, sizeof(err)) != 0) {
            fprintf(stderr, "lslam run: %s\n", err);
            return 1;
        }
        d = &sn.d;
        starry_params(&sn, &prm);
        printf("dataset starry-night: %zu steps, %.1f s, %zu stereo points of %zu landmarks (%zu refused)\n", d->n,
               (double)(d->t_us[d->n - 1] - d->t_us[0]) * 1e-6, d->n_obs, d->n_lm, sn.refused);
    } else {
        sim3_config_t cfg;
        sim3_info_t info;
        if (sim3_make(scenario, sim_seed, &sim, &cfg, &info, err, sizeof(err)) != 0) {
            fprintf(stderr, "lslam run: %s\n", err);
            return 1;
        }
        d = &sim;
        sim3_params(&cfg, &prm);
        printf("scenario %s (seed %llu): %zu steps, %.1f m, %.1f m of climb, %zu landmarks observed, %.1f in view "
               "per scan (at most %zu)\n", scenario, (unsigned long long)sim_seed, d->n, info.path_m, info.climb_m,
               info.observed, info.in_view_mean, info.in_view_max);
    }
    drive3_apply_options("run", v, spec, n, &prm, &seed); /* checked above */
    keep_opts_t keep;
    const int krc = keep_opts_parse("run", v, spec, n, &keep);
    if (krc != 0) {
        starry_free(&sn);
        drive3_free(&sim);
        return krc;
    }
    prm.localise = keep.localise;
    const unsigned np = prm.n_particles;
    const int known = prm.known_association != 0u;
    const char *traj = cli_get(v, spec, n, "trajectory");
    FILE *tf = NULL;
    int rc = 0;
    drive3_result_t r;
    const char *plot = cli_get(v, spec, n, "plot");
    const char *trace_name = cli_get(v, spec, n, "trace");
    drive3_trace_t tr;
    memset(&tr, 0, sizeof(tr));
    if (plot != NULL) {
        tr.est = calloc(d->n, sizeof(*tr.est));
        tr.map_cap = LSLAM3_MAX_LANDMARKS;
        tr.map = calloc(tr.map_cap, sizeof(*tr.map));
    }
    if (plot != NULL && (tr.est == NULL || tr.map == NULL)) {
        fprintf(stderr, "lslam run: out of memory\n");
        rc = 1;
    } else if (traj && (tf = fopen(traj, "w")) == NULL) {
        fprintf(stderr, "lslam run: cannot write %s: %s\n", traj, strerror(errno));
        rc = 1;
    } else if (trace_name && (tr.steps = fopen(trace_name, "w")) == NULL) {
        fprintf(stderr, "lslam run: cannot write %s: %s\n", trace_name, strerror(errno));
        if (tf) fclose(tf);
        rc = 1;
    } else {
        if (tr.steps != NULL) eval_trace_header(tr.steps);
        rc = drive3_run_traced(d, &prm, seed, &keep, cli_has(v, spec, n, "heading-oracle"), tf, &r,
                               plot != NULL || trace_name != NULL ? &tr : NULL, err, sizeof(err)) != 0;
        if (tf && fclose(tf) != 0) rc = 1;
        if (tr.steps && fclose(tr.steps) != 0) rc = 1;
        if (rc != 0) fprintf(stderr, "lslam run: %s\n", err);
    }
    tr.particles = prm.n_particles;
    if (rc == 0 && plot != NULL && plot3(plot, logdir != NULL ? logname : what, fname, d, &tr, &r) != 0) rc = 1;
    free(tr.est);
    free(tr.map);
    const int scored = d->has_truth;
    starry_free(&sn);
    drive3_free(&sim);
    keep_opts_free(&keep);
    if (rc != 0) return 1;
    printf("%s (6-DoF), %u particles, seed %llu, %s association\n", fname, (unsigned)np, (unsigned long long)seed,
           known ? "known" : "unknown");
    if (scored) {
        printf("  position error: mean %.3f m, final %.3f m (dead reckoning mean %.3f m)\n", r.pos_err_mean,
               r.pos_err_final, r.dr_pos_err_mean);
        if (!isnan(r.loop_closure_error_m)) printf("  at the loop's closure: %.3f m\n", r.loop_closure_error_m);
        printf("  rotation error: mean %.2f deg (dead reckoning mean %.2f deg)\n", r.rot_err_mean_deg,
               r.dr_rot_err_mean_deg);
        printf("  position NEES mean %.2f, median %.2f (3 expected; the particles' mixture covariance)\n",
               r.nees_mean, r.nees_median);
        if (r.true_landmarks > 0u && isfinite(r.assoc.right))
            eval_assoc_print(stdout, r.landmarks, r.true_landmarks, r.map_ospa_m, &r.assoc);
        else if (r.true_landmarks > 0u)
            printf("  map: %u landmarks for %u true (observed), OSPA %.3f m (c 1 m, p 2)\n", r.landmarks,
                   r.true_landmarks, r.map_ospa_m);
    } else {
        printf("  no truth: errors not scored (the estimate: --trajectory)\n");
    }
    printf("  %u landmarks mapped (%u new ones without room), resampling in %.0f %% of the scans; time per "
           "step: median %.4f ms, p99 %.4f ms, max %.4f ms\n", r.landmarks, r.pool_full, 100.0 * r.resample_share,
           r.ms_median, r.ms_p99, r.ms_max);
    printf("  numeric faults %u, negative variances repaired %u\n", r.numeric_faults, r.psd_repairs);
    if (r.capped != 0u) printf("  max_updates: %u matched observations left out of the updates\n", r.capped);
    if (r.joint_runs != 0u)
        printf("  joint compatibility: %u searches, %u observations left without their candidates, %u cut short\n",
               r.joint_runs, r.joint_unpaired, r.joint_cut);
    if (prm.localise != 0u) printf("  localising: %u observations no landmark of the map explained (not mapped)\n", r.unmapped);
    if (r.retired != 0u) printf("  retirement: %u landmarks deleted as contradicted\n", r.retired);
    if (prm.band_new_scans != 0u)
        printf("  the band's new landmarks (fresh within %u scans, %g m apart): %u started\n",
               (unsigned)prm.band_new_scans, (double)prm.band_new_sep_m, r.band_started);
    if (prm.promote_hits > 1u)
        printf("  tentative landmarks: %u confirmed, %u deleted unconfirmed (promote %u in %u scans%s)\n", r.promoted,
               r.deleted, (unsigned)prm.promote_hits, (unsigned)prm.promote_scans,
               prm.delete_misses != 0u ? ", or missed in view in a row as often as --delete-misses" : "");
    if (prm.p_detect > 0.0f)
        printf("  misses in the weights: p_detect %g, after a miss %g\n", (double)prm.p_detect,
               (double)(prm.p_redetect > 0.0f ? prm.p_redetect : prm.p_detect));
    if (prm.revisit_min != 0u)
        printf("  revisit registration: %u particle scans registered to the old map, %u refused as ambiguous\n", r.revisits,
               r.revisit_refused);
    const char *json = cli_get(v, spec, n, "json");
    if (json != NULL) {
        FILE *jf = fopen(json, "w");
        if (jf == NULL) {
            fprintf(stderr, "lslam run: cannot write %s: %s\n", json, strerror(errno));
            return 1;
        }
        /* every number that can be missing (no truth, no loop, no map) through j6: null */
        fprintf(jf, "{\"%s\": \"%s\", \"filter\": \"%s\", \"particles\": %u, \"seed\": %llu, \"steps\": %zu,\n ",
                logdir != NULL ? "log" : scenario != NULL ? "scenario" : "dataset", what, fname, (unsigned)np,
                (unsigned long long)seed, r.steps);
        fprintf(jf, "\"position_error_m\": {\"mean\": ");
        j6(jf, NULL, r.pos_err_mean);
        j6(jf, "final", r.pos_err_final);
        fputc('}', jf);
        if (!isnan(r.loop_closure_error_m)) j6(jf, "loop_closure_error_m", r.loop_closure_error_m);
        fprintf(jf, ", \"rotation_error_deg\": {\"mean\": ");
        j6(jf, NULL, r.rot_err_mean_deg);
        fputs("},\n", jf);
        fprintf(jf, " \"true_landmarks\": %u", r.true_landmarks);
        j6(jf, "nees_position", r.nees_mean);
        j6(jf, "nees_position_median", r.nees_median);
        j6(jf, "map_ospa_m", r.map_ospa_m);
        json_assoc(jf, &r.assoc);
        fprintf(jf, ", \"dead_reckoning_error_m\": {\"mean\": ");
        json_num(jf, r.dr_pos_err_mean);
        fprintf(jf, "}, \"dead_reckoning_rotation_error_deg\": {\"mean\": ");
        json_num(jf, r.dr_rot_err_mean_deg);
        fprintf(jf, "},\n \"time_per_step_ms\": {\"median\": %.6f, \"p99\": %.6f, \"max\": %.6f}, \"landmarks\": %u, "
                    "\"pool_full\": %u, \"resamples\": %u, \"resample_share\": %.6f, \"numeric_faults\": %u, "
                    "\"psd_repairs\": %u, \"unmapped\": %u, \"joint_runs\": %u, \"joint_unpaired\": %u, "
                    "\"joint_cut\": %u, \"retired\": %u, \"band_started\": %u, \"revisits\": %u, \"promoted\": %u, \"deleted\": %u, "
                    "\"band_new_scans\": %u, \"band_new_sep_m\": %g, \"p_detect\": %g, \"p_redetect\": %g}\n",
                r.ms_median, r.ms_p99, r.ms_max, r.landmarks, r.pool_full, r.resamples, r.resample_share,
                r.numeric_faults, r.psd_repairs, r.unmapped, r.joint_runs, r.joint_unpaired, r.joint_cut, r.retired,
                r.band_started, r.revisits, r.promoted, r.deleted, (unsigned)prm.band_new_scans,
                (double)prm.band_new_sep_m, (double)prm.p_detect, (double)prm.p_redetect);
        if (fclose(jf) != 0) return 1;
    }
    /* the exact variant is the accuracy ceiling only while every landmark has its dense slot: one
     * dropped for want of room, and it is neither exact nor what its name says - refuse loudly */
    const uint32_t lost = exact_lost(prm.kind, r.pool_full, 0u);
    if (lost > 0u) return exact_refuse("run", 6, what, lost, 1, 1);
    return 0;
}

static int cmd_run(int argc, char **argv)
{
    const size_t N = NOPT(k_run_opts);
    cli_vals_t v;
    const int rc = cli_parse(argc, argv, "run", "[options] LOG | --dataset NAME", k_run_opts, N, &v);
    if (rc != 0) return rc > 0 ? 0 : 2;
    const char *dataset = cli_get(&v, k_run_opts, N, "dataset");
    if ((dataset == NULL && cli_get(&v, k_run_opts, N, "scenario") == NULL) != (v.n_pos == 1)) {
        fprintf(stderr, "lslam run: give exactly one LOG (a directory written by 'lslam sim', or its log.txt) or "
                        "--dataset NAME\n");
        return 2;
    }
    const char *scenario = cli_get(&v, k_run_opts, N, "scenario");
    if (scenario != NULL) {
        if (!sim3_is(scenario) || dataset != NULL) {
            fprintf(stderr, "lslam run: --scenario: a 3-D scenario simulated in memory (3d-noloop, 3d-loop32, "
                            "3d-loop64), without --dataset; planar scenarios: lslam sim, then lslam run LOG\n");
            return 2;
        }
        return run_3d(&v, k_run_opts, N, scenario, NULL);
    }
    if (dataset != NULL && strcmp(dataset, "starry-night") == 0) {
        return run_3d(&v, k_run_opts, N, NULL, NULL);
    }
    if (dataset == NULL && log3_is(v.pos[0])) {
        return run_3d(&v, k_run_opts, N, NULL, v.pos[0]);
    }
    if (dataset != NULL && !dataset_is(dataset)) {
        fprintf(stderr, "lslam run: --dataset: unknown dataset '%s' (victoria-park, car-park, starry-night)\n",
                dataset);
        return 2;
    }
    lslam_filter_kind_t kind = LSLAM_FILTER_LSLAM;
    const char *s = cli_get(&v, k_run_opts, N, "filter");
    if (s && lslam_filter_parse(s, &kind) != LSLAM_OK) {
        fprintf(stderr, "lslam run: --filter: unknown filter '%s' (lslam, lslam-exact, lslam-paper, fastslam1, "
                        "fastslam2)\n", s);
        return 2;
    }
    uint64_t np = 20;
    uint64_t seed = 1;
    if ((s = cli_get(&v, k_run_opts, N, "particles")) && cli_u64("run", "particles", s, 1, LSLAM_MAX_PARTICLES, &np))
        return 2;
    if ((s = cli_get(&v, k_run_opts, N, "seed")) && cli_u64("run", "seed", s, 0, UINT64_MAX, &seed)) return 2;
    run_opts_t so; /* the smoothing options, checked before any data is read */
    memset(&so, 0, sizeof(so));
    if (apply_smooth("run", &v, k_run_opts, N, &so) != 0) return 2;
    drive_log_t g;
    char err[512];
    if (dataset != NULL) {
        dataset_info_t info;
        const int lrc = load_dataset("run", dataset, &v, k_run_opts, N, &g, &info);
        if (lrc != 0) return lrc == -2 ? 2 : 1;
        print_dataset_info(stdout, dataset, &info);
    } else if (log_read_dir(&g, v.pos[0], err, sizeof(err)) != 0) {
        fprintf(stderr, "lslam run: %s\n", err);
        return 1;
    }
    run_opts_t o;
    memset(&o, 0, sizeof(o));
    run_params_for_log(&g, kind, (uint16_t)np, &o.prm);
    if (apply_tuning("run", &v, k_run_opts, N, &o.prm) != 0) {
        log_free(&g);
        return 2;
    }
    o.seed = seed;
    o.heading_oracle = cli_has(&v, k_run_opts, N, "heading-oracle");
    keep_opts_t keep;
    const int krc = keep_opts_parse("run", &v, k_run_opts, N, &keep);
    if (krc != 0) {
        log_free(&g);
        return krc;
    }
    if (keep.resume != NULL && (so.smooth || cli_get(&v, k_run_opts, N, "smoothed-trajectory") != NULL ||
                                cli_get(&v, k_run_opts, N, "batch-trajectory") != NULL)) {
        fprintf(stderr, "lslam run: --resume takes the filter as it was: no smoothing (its lineage is not kept)\n");
        keep_opts_free(&keep);
        log_free(&g);
        return 2;
    }
    o.keep = &keep;
    o.prm.localise = keep.localise;
    const char *traj = cli_get(&v, k_run_opts, N, "trajectory");
    if (traj && (o.trajectory = fopen(traj, "w")) == NULL) {
        fprintf(stderr, "lslam run: cannot write %s: %s\n", traj, strerror(errno));
        keep_opts_free(&keep);
        log_free(&g);
        return 1;
    }
    const char *trace_name = cli_get(&v, k_run_opts, N, "trace");
    if (trace_name && (o.trace = fopen(trace_name, "w")) == NULL) {
        fprintf(stderr, "lslam run: cannot write %s: %s\n", trace_name, strerror(errno));
        if (o.trajectory) fclose(o.trajectory);
        keep_opts_free(&keep);
        log_free(&g);
        return 1;
    }
    const char *straj = cli_get(&v, k_run_opts, N, "smoothed-trajectory");
    const char *btraj = cli_get(&v, k_run_opts, N, "batch-trajectory");
    o.smooth = so.smooth || straj != NULL || btraj != NULL;
    o.batch_sigma_range_m = so.batch_sigma_range_m;
    o.batch_sigma_bearing_rad = so.batch_sigma_bearing_rad;
    if ((straj && (o.smoothed_trajectory = fopen(straj, "w")) == NULL) ||
        (btraj && (o.batch_trajectory = fopen(btraj, "w")) == NULL)) {
        fprintf(stderr, "lslam run: cannot write %s: %s\n", o.smoothed_trajectory == NULL && straj ? straj : btraj,
                strerror(errno));
        if (o.trajectory) fclose(o.trajectory);
        if (o.trace) fclose(o.trace);
        if (o.smoothed_trajectory) fclose(o.smoothed_trajectory);
        keep_opts_free(&keep);
        log_free(&g);
        return 1;
    }
    lslam_filter_t *f = filter_alloc();
    run_result_t r;
    int ret = 0;
    if (f == NULL || run_filter(&g, &o, f, &r) != 0) {
        fprintf(stderr, "lslam run: %s\n", f ? r.err : "out of memory");
        ret = 1;
    } else {
        double dr = run_dead_reckoning(&g, NULL, NULL);
        if (g.n_gps) {
            double dr_raw;
            run_dead_reckoning_gps(&g, &dr_raw, &dr);
        }
        print_run_summary(stdout, lslam_filter_name(kind), (unsigned)np, &r, dr);
        const uint32_t lost = exact_lost(kind, r.cnt.pool_full, r.cnt.dense_full);
        if (lost > 0u) ret = exact_refuse("run", 2, g.meta.scenario, lost, 1, 1); /* the outputs are written */
        if (r.smooth_err[0] != '\0') {
            fprintf(stderr, "lslam run: %s\n", r.smooth_err);
            ret = 1; /* asked for and not delivered; the online outputs are still written */
        }
        if (r.cnt.time_gaps > 0) {
            fprintf(stderr, "lslam run: the log has %u gaps longer than %u ms between samples: the motion over "
                            "each was integrated over %u ms only\n", r.cnt.time_gaps, o.prm.max_gap_ms, o.prm.max_gap_ms);
            ret = 1; /* the outputs are written; the input was not what a vehicle records */
        }
        const char *jf = cli_get(&v, k_run_opts, N, "json");
        if (jf) {
            FILE *fp = fopen(jf, "w");
            if (fp == NULL) {
                fprintf(stderr, "lslam run: cannot write %s: %s\n", jf, strerror(errno));
                ret = 1;
            } else {
                json_run(fp, lslam_filter_name(kind), (unsigned)np, &r, dr);
                fputc('\n', fp);
                fclose(fp);
            }
        }
        char serr[700];
        if (keep.save_map != NULL && map_file_write(f, lslam_best_particle(f), keep.save_map, serr, sizeof(serr)) != 0) {
            fprintf(stderr, "lslam run: --save-map: %s\n", serr);
            ret = 1;
        }
        const char *lf = cli_get(&v, k_run_opts, N, "landmarks");
        if (lf) {
            FILE *fp = fopen(lf, "w");
            if (fp == NULL) {
                fprintf(stderr, "lslam run: cannot write %s: %s\n", lf, strerror(errno));
                ret = 1;
            } else {
                for (size_t i = 0; i < r.n_map; i++) fprintf(fp, "%.4f %.4f\n", r.map[i][0], r.map[i][1]);
                fclose(fp);
            }
        }
        const char *pf = cli_get(&v, k_run_opts, N, "plot");
        if (pf) {
            char title[256];
            if (r.has_gps)
                snprintf(title, sizeof(title), "%s, %s, %u particles: error against GPS %.2f m aligned, %.2f m not "
                         "aligned (path drawn not aligned)", g.meta.scenario, lslam_filter_name(kind), (unsigned)np,
                         r.pos_err_mean, r.pos_err_raw_mean);
            else
                snprintf(title, sizeof(title), "%s, %s, %u particles: mean error %.2f m", g.meta.scenario,
                         lslam_filter_name(kind), (unsigned)np, r.pos_err_mean);
            if (plot_run(pf, title, &g, &r) != 0) ret = 1;
            else printf("picture: %s\n", pf);
        }
        run_result_free(&r);
    }
    if (o.trajectory) fclose(o.trajectory);
    if (o.trace && fclose(o.trace) != 0) ret = 1;
    if (o.smoothed_trajectory) fclose(o.smoothed_trajectory);
    if (o.batch_trajectory) fclose(o.batch_trajectory);
    free(f);
    keep_opts_free(&keep);
    log_free(&g);
    return ret;
}

/* ---- demo ----------------------------------------------------------------------------- */
static const cli_opt_t k_demo_opts[] = {
    {"out", 1, "output directory (default build/demo)"},
    {"seed", 1, "seed of the drive and the filter (default 1)"},
    {"particles", 1, "particles (default 20)"},
};

static int mkdir_p(const char *path)
{
    char buf[4096];
    snprintf(buf, sizeof(buf), "%s", path);
    for (char *p = buf + 1; *p; p++) {
        if (*p == '/') {
            *p = '\0';
            if (mkdir(buf, 0777) != 0 && errno != EEXIST) return -1;
            *p = '/';
        }
    }
    return (mkdir(buf, 0777) != 0 && errno != EEXIST) ? -1 : 0;
}

static int cmd_demo(int argc, char **argv)
{
    const size_t N = NOPT(k_demo_opts);
    cli_vals_t v;
    const int rc = cli_parse(argc, argv, "demo", "[options]", k_demo_opts, N, &v);
    if (rc != 0) return rc > 0 ? 0 : 2;
    if (cli_no_positional("demo", &v) != 0) return 2;
    const char *out = cli_get(&v, k_demo_opts, N, "out");
    if (out == NULL) out = "build/demo";
    uint64_t seed = 1;
    uint64_t np = 20;
    const char *s;
    if ((s = cli_get(&v, k_demo_opts, N, "seed")) && cli_u64("demo", "seed", s, 0, UINT64_MAX, &seed)) return 2;
    if ((s = cli_get(&v, k_demo_opts, N, "particles")) && cli_u64("demo", "particles", s, 1, LSLAM_MAX_PARTICLES, &np))
        return 2;
    if (mkdir_p(out) != 0) {
        fprintf(stderr, "lslam demo: cannot create %s: %s\n", out, strerror(errno));
        return 1;
    }
    sim_config_t c;
    char err[512];
    if (sim_scenario("planar-paper", NULL, NULL, &c, err, sizeof(err)) != 0) {
        fprintf(stderr, "lslam demo: %s\n", err);
        return 1;
    }
    drive_log_t g;
    char dir[4200];
    snprintf(dir, sizeof(dir), "%s/drive", out);
    if (sim_run(&c, seed, &g) != 0 || log_write_dir(&g, dir) != 0) return 1;
    printf("simulated drive 'planar-paper' (seed %llu): %zu landmarks, 30 m / 120 deg laser, sigma_v %.2f m/s, "
           "sigma_steer %.1f deg -> %s\n", (unsigned long long)seed, c.n_lm, c.sigma_v, c.sigma_steer * 180 / M_PI, dir);
    run_opts_t o;
    memset(&o, 0, sizeof(o));
    run_params_for_log(&g, LSLAM_FILTER_LSLAM, (uint16_t)np, &o.prm);
    o.seed = seed;
    lslam_filter_t *f = filter_alloc();
    run_result_t r;
    if (f == NULL || run_filter(&g, &o, f, &r) != 0) {
        fprintf(stderr, "lslam demo: %s\n", f ? r.err : "out of memory");
        free(f);
        return 1;
    }
    const double dr = run_dead_reckoning(&g, NULL, NULL);
    print_run_summary(stdout, "lslam", (unsigned)np, &r, dr);
    char pf[4200];
    snprintf(pf, sizeof(pf), "%s/demo.svg", out);
    char title[256];
    snprintf(title, sizeof(title), "planar-paper, L-SLAM %u particles: mean error %.2f m (dead reckoning %.2f m)",
             (unsigned)np, r.pos_err_mean, dr);
    const int prc = plot_run(pf, title, &g, &r);
    if (prc == 0) printf("picture: %s\n", pf);
    run_result_free(&r);
    free(f);
    log_free(&g);
    sim_config_free(&c);
    return prc == 0 ? 0 : 1;
}

/* ---- detect: the core's tree detector against the reference detections ------------------- */
static const cli_opt_t k_detect_opts[] = {
    {"data", 1, "data root holding the downloaded datasets (default $LSLAM_DATA, else data/)"},
    {"scans", 1, "raw scans to check (default 2000: all there are)"},
    {"tol-range", 1, "match tolerance in range [m] (default 0.05)"},
    {"tol-bearing-deg", 1, "match tolerance in bearing [deg] (default 0.25: half a beam)"},
    {"list-extra", 0, "list the detections that match no reference tree"},
};

static int cmd_detect(int argc, char **argv)
{
    const size_t N = NOPT(k_detect_opts);
    cli_vals_t v;
    const int rc = cli_parse(argc, argv, "detect", "[options]", k_detect_opts, N, &v);
    if (rc != 0) return rc > 0 ? 0 : 2;
    if (cli_no_positional("detect", &v) != 0) return 2;
    uint64_t scans = 2000;
    double tr = 0.05, tb = 0.25;
    const char *s;
    if ((s = cli_get(&v, k_detect_opts, N, "scans")) && cli_u64("detect", "scans", s, 1, 100000, &scans)) return 2;
    if ((s = cli_get(&v, k_detect_opts, N, "tol-range")) && cli_f64("detect", "tol-range", s, 0, 10, &tr)) return 2;
    if ((s = cli_get(&v, k_detect_opts, N, "tol-bearing-deg")) && cli_f64("detect", "tol-bearing-deg", s, 0, 90, &tb))
        return 2;
    detector_check_t c;
    char err[1024];
    if (dataset_detector_check(cli_get(&v, k_detect_opts, N, "data"), (size_t)scans, tr, tb * M_PI / 180.0, &c,
                               cli_has(&v, k_detect_opts, N, "list-extra") ? stdout : NULL, err, sizeof(err)) != 0) {
        fprintf(stderr, "lslam detect: %s\n", err);
        return 1;
    }
    printf("tree detector on %zu raw Victoria Park scans: %zu reference trees, %zu detections; found %zu (%.2f %%), "
           "extra %zu (%.2f %% of the detections)\n", c.scans, c.reference, c.detected, c.found,
           c.reference ? 100.0 * (double)c.found / (double)c.reference : 0.0, c.extra,
           c.detected ? 100.0 * (double)c.extra / (double)c.detected : 0.0);
    printf("match rule: same scan, |range| < %.3f m, |bearing| < %.3f deg, one to one; over the matches: max "
           "|range| %.5f m, |bearing| %.5f deg, |diameter| %.5f m\n", tr, tb, c.max_range_diff,
           c.max_bearing_diff * 180.0 / M_PI, c.max_size_diff);
    return 0;
}

/* ---- sizes ---------------------------------------------------------------------------- */
static int cmd_sizes(int argc, char **argv)
{
    cli_vals_t v;
    const int rc = cli_parse(argc, argv, "sizes", "(no options: the memory footprint of this build)", NULL, 0, &v);
    if (rc != 0) return rc > 0 ? 0 : 2;
    if (cli_no_positional("sizes", &v) != 0) return 2;
    /* the library's key, not this file's: a tool built against another core would say so */
    printf("lslam %s, build key 0x%08x (a program compiled with other capacities than these is refused by "
           "lslam_init: LSLAM_ERR_BUILD)\n", LSLAM_VERSION_STRING, (unsigned)lslam_build_key());
    printf("capacities (include/lslam/config.h):\n"
           "  planar: LSLAM_MAX_PARTICLES %d, LSLAM_MAX_LANDMARKS %d, LSLAM_MAX_ACTIVE %d, LSLAM_MAX_TENTATIVE %d,\n"
           "          LSLAM_MAX_OBS %d, LSLAM_MAX_CANDIDATES %d, LSLAM_GRID_BUCKETS %d, LSLAM_WITH_PAPER %d,\n"
           "          LSLAM_SMOOTH_WINDOW %d, LSLAM_SMOOTH_OBS %d, LSLAM_DKF_PASS_ROWS %d\n"
           "  6-DoF:  LSLAM3_MAX_ACTIVE %d, LSLAM3_MAX_LANDMARKS %d, LSLAM3_MAX_OBS %d, LSLAM_PROPOSAL_STACK %d\n"
           "  runner: LSLAM_RUNNER_ODOM %d, LSLAM_RUNNER_SCANS %d; detectors: LSLAM_MAX_BEAMS %d\n",
           LSLAM_MAX_PARTICLES, LSLAM_MAX_LANDMARKS, LSLAM_MAX_ACTIVE, LSLAM_MAX_TENTATIVE, LSLAM_MAX_OBS,
           LSLAM_MAX_CANDIDATES, LSLAM_GRID_BUCKETS, LSLAM_WITH_PAPER, LSLAM_SMOOTH_WINDOW, LSLAM_SMOOTH_OBS,
           LSLAM_DKF_PASS_ROWS, LSLAM3_MAX_ACTIVE, LSLAM3_MAX_LANDMARKS, LSLAM3_MAX_OBS, LSLAM_PROPOSAL_STACK,
           LSLAM_RUNNER_ODOM, LSLAM_RUNNER_SCANS, LSLAM_MAX_BEAMS);
    printf("sizeof(lslam_filter_t)         = %zu bytes (%.2f MiB)\n", sizeof(lslam_filter_t),
           (double)sizeof(lslam_filter_t) / 1048576.0);
    printf("sizeof(lslam_particle_t)       = %zu bytes\n", sizeof(lslam_particle_t));
    printf("sizeof(lslam_landmark_t)       = %zu bytes\n", sizeof(lslam_landmark_t));
    printf("sizeof(lslam3_filter_t)        = %zu bytes (%.2f MiB; 6-DoF)\n", sizeof(lslam3_filter_t),
           (double)sizeof(lslam3_filter_t) / 1048576.0);
    printf("sizeof(lslam_runner_t)         = %zu bytes\n", sizeof(lslam_runner_t));
    printf("sizeof(lslam3_runner_t)        = %zu bytes (6-DoF)\n", sizeof(lslam3_runner_t));
    printf("sizeof(lslam_detect_scratch_t) = %zu bytes (the detectors' caller-owned scratch)\n",
           sizeof(lslam_detect_scratch_t));
    return 0;
}

static void usage(FILE *fp)
{
    fprintf(fp, "usage: lslam COMMAND [options]   (lslam COMMAND --help for its options)\n"
                "  sim     simulate a drive into a log directory (planar-paper, planar-webmap, planar-diffdrive, planar-indoor;\n"
                "          6-DoF: 3d-noloop, 3d-loop32, 3d-loop64)\n"
                "  run     run one filter on a log, a dataset or a simulated scenario and print the errors\n"
                "  bench   the paper's protocol: filters x particle counts x Monte Carlo runs\n"
                "  demo    simulate planar-paper, run L-SLAM, print the errors, draw a picture\n"
                "  detect  the core's tree detector against the reference Victoria Park detections\n"
                "  convert a drive (dataset or log) as a vehicle records it: candump log + LCM event log\n"
                "  replay  a candump log + an LCM event log through the live process's decoders and runner\n"
                "  live    the onboard process: CAN and LCM in, the filter, pose / map / status out on LCM\n"
                "  map     show a map file (lslam map show F [--json]): its header and landmarks\n"
                "  sizes   memory footprint of this build\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    const char *c = argv[1];
    if (strcmp(c, "sim") == 0) return cmd_sim(argc - 2, argv + 2);
    if (strcmp(c, "run") == 0) return cmd_run(argc - 2, argv + 2);
    if (strcmp(c, "bench") == 0) return cmd_bench(argc - 2, argv + 2);
    if (strcmp(c, "demo") == 0) return cmd_demo(argc - 2, argv + 2);
    if (strcmp(c, "sizes") == 0) return cmd_sizes(argc - 2, argv + 2);
    if (strcmp(c, "detect") == 0) return cmd_detect(argc - 2, argv + 2);
    if (strcmp(c, "convert") == 0) return cmd_convert(argc - 2, argv + 2);
    if (strcmp(c, "replay") == 0) return cmd_replay(argc - 2, argv + 2);
    if (strcmp(c, "live") == 0) return cmd_live(argc - 2, argv + 2);
    if (strcmp(c, "map") == 0) return cmd_map(argc - 2, argv + 2);
    if (strcmp(c, "--help") == 0 || strcmp(c, "-h") == 0 || strcmp(c, "help") == 0) {
        usage(stdout);
        return 0;
    }
    fprintf(stderr, "lslam: unknown command '%s'\n", c);
    usage(stderr);
    return 2;
}
