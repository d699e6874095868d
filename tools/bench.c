/* lslam bench: the paper's protocol (R Monte Carlo runs per cell, the same simulated drive for
 * every filter in a run), a Table-2-like table, paired per-run ratios with 95 % intervals, the
 * iso-accuracy cost comparison, and the speed-noise x steering-noise sweep. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bench3.h"
#include "common.h"
#include "svg.h"

#define NOPT(a) (sizeof(a) / sizeof((a)[0]))
#define MAXF 5
#define MAXN 8

typedef struct {
    lslam_filter_kind_t kind;
    unsigned particles;
    double *err, *feat, *res, *nees, *nees_med, *total;
    double *raw, *map; /* real data: error against GPS not aligned, map error against surveyed landmarks */
    double *sm, *bt;   /* --smooth: the smoothed lineage's and the batch reference's error */
    double *lin;       /* --smooth: the final best particle's lineage, its own filtered positions */
    double *lms;       /* landmarks in the best map at the end */
    double *head;      /* mean heading error [deg] */
    double *ospa, *assoc; /* simulated: the map's OSPA, the heaviest particle's association right */
    double *block;     /* one allocation holding the per-run arrays above */
    double *times;
    size_t n_times, cap_times;
    size_t fails;
    size_t smooth_fails; /* --smooth: runs whose smoothing failed (their smoothing columns are NaN) */
    size_t exact_bad;    /* lslam-exact: runs where it was not exact (a landmark without a dense slot) */
    uint32_t exact_lost; /* ... and the most landmarks it could not hold in one run */
} cell_t;

typedef struct {
    lslam_filter_kind_t kinds[MAXF];
    size_t nf;
    unsigned parts[MAXN];
    size_t np;
    size_t runs;
    uint64_t seed;
    int quiet;
    int smooth; /* --smooth or --batch-noise: the smoothing columns are printed */
} grid_t;

static const cli_opt_t k_opts[] = {
    {"scenario", 1, "planar-paper (default), planar-webmap, planar-diffdrive, planar-indoor, or a dataset: victoria-park, car-park; "
                    "6-DoF: 3d-noloop, 3d-loop32, 3d-loop64, starry-night"},
    {"filters", 1, "comma list (default lslam,lslam-exact,lslam-paper,fastslam1,fastslam2)"},
    {"particles", 1, "comma list (default 4,10,20,40)"},
    {"runs", 1, "Monte Carlo runs per cell (default 20)"},
    {"seed", 1, "first seed; run r uses seed + r for the drive and the filters (default 1)"},
    {"json", 1, "write the results as JSON"},
    {"map", 1, "Octave text map replacing the scenario's"},
    SIM_DRIVE_OPTS,
    {"sweep", 0, "sweep speed x steering noise: L-SLAM / FastSLAM 1.0 error ratio per cell"},
    {"sweep-v", 1, "sweep: speed noise values [m/s] (default 0.1,0.3,0.7,1.0)"},
    {"sweep-steer-deg", 1, "sweep: steering noise values [deg] (default 0.5,1,3)"},
    {"plot", 1, "sweep: SVG file prefix for the ratio tables"},
    {"quiet", 0, "no progress lines"},
    SMOOTH_OPTS,
    DATASET_OPTS,
    FILTER_TUNING_OPTS,
};
#define NK NOPT(k_opts)

static void cell_push_times(cell_t *c, const run_result_t *r)
{
    if (c->n_times + r->steps > c->cap_times) {
        size_t nc = c->cap_times ? c->cap_times : 4096;
        while (nc < c->n_times + r->steps) nc *= 2;
        double *p = realloc(c->times, nc * sizeof(double));
        if (p == NULL) return;
        c->times = p;
        c->cap_times = nc;
    }
    memcpy(c->times + c->n_times, r->step_ms, r->steps * sizeof(double));
    c->n_times += r->steps;
}

static void cells_free(cell_t *cells, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        free(cells[i].block);
        free(cells[i].times);
    }
}

/* run every filter x particle count on `runs` drives (simulated with seed + r, or the real log
 * `real` with filter seed + r); cells[f * np + p] */
static int bench_grid(const sim_config_t *c, const drive_log_t *real, const grid_t *gr, const cli_vals_t *v,
                      cell_t *cells, double *dr, lslam_filter_t *f)
{
    const size_t nc = gr->nf * gr->np;
    for (size_t i = 0; i < nc; i++) {
        memset(&cells[i], 0, sizeof(cells[i]));
        cells[i].kind = gr->kinds[i / gr->np];
        cells[i].particles = gr->parts[i % gr->np];
        cell_t *cl = &cells[i];
        double **arrays[] = {&cl->err, &cl->feat, &cl->res, &cl->nees, &cl->nees_med, &cl->total,
                             &cl->raw, &cl->map, &cl->sm, &cl->bt, &cl->lin, &cl->lms, &cl->ospa, &cl->assoc, &cl->head};
        const size_t na = sizeof(arrays) / sizeof(arrays[0]);
        cl->block = calloc(na * gr->runs, sizeof(double));
        if (cl->block == NULL) return -1;
        for (size_t a = 0; a < na; a++) *arrays[a] = cl->block + a * gr->runs;
    }
    for (size_t r = 0; r < gr->runs; r++) {
        drive_log_t g;
        const uint64_t seed = gr->seed + r;
        if (real != NULL) {
            g = *real; /* shared, not freed here */
            double dr_raw;
            run_dead_reckoning_gps(&g, &dr_raw, &dr[r]);
        } else {
            if (sim_run(c, seed, &g) != 0) return -1;
            dr[r] = run_dead_reckoning(&g, NULL, NULL);
        }
        for (size_t i = 0; i < nc; i++) {
            cell_t *cl = &cells[i];
            run_opts_t o;
            memset(&o, 0, sizeof(o));
            run_params_for_log(&g, cl->kind, (uint16_t)cl->particles, &o.prm);
            if (apply_tuning("bench", v, k_opts, NK, &o.prm) != 0 || apply_smooth("bench", v, k_opts, NK, &o) != 0) {
                if (real == NULL) log_free(&g);
                return -1;
            }
            o.seed = seed;
            run_result_t res;
            if (run_filter(&g, &o, f, &res) != 0) {
                fprintf(stderr, "lslam bench: %s N=%u seed %llu: %s\n", lslam_filter_name(cl->kind), cl->particles,
                        (unsigned long long)seed, res.err);
                cl->err[r] = cl->feat[r] = cl->res[r] = cl->nees[r] = cl->nees_med[r] = cl->total[r] = NAN;
                cl->raw[r] = cl->map[r] = cl->sm[r] = cl->bt[r] = cl->lin[r] = cl->lms[r] = NAN;
                cl->ospa[r] = cl->assoc[r] = cl->head[r] = NAN;
                cl->fails++;
                run_result_free(&res);
                continue;
            }
            const uint32_t lost = exact_lost(cl->kind, res.cnt.pool_full, res.cnt.dense_full);
            if (lost > 0u) {
                cl->exact_bad++;
                if (lost > cl->exact_lost) cl->exact_lost = lost;
            }
            cl->err[r] = res.pos_err_mean;
            cl->lms[r] = (double)res.landmarks;
            cl->head[r] = res.heading_err_mean_deg;
            cl->ospa[r] = res.ospa_m;
            cl->assoc[r] = res.assoc.right;
            cl->feat[r] = res.feat_err_mean;
            cl->res[r] = res.resample_pct;
            cl->nees[r] = res.nees_mean;
            cl->nees_med[r] = res.nees_median;
            cl->total[r] = res.total_s;
            cl->raw[r] = res.has_gps ? res.pos_err_raw_mean : NAN;
            cl->map[r] = res.has_gps && res.map_total ? res.map_err_mean : NAN;
            if (res.smooth_err[0] != '\0') {
                fprintf(stderr, "lslam bench: %s N=%u seed %llu: %s (the online run counts)\n",
                        lslam_filter_name(cl->kind), cl->particles, (unsigned long long)seed, res.smooth_err);
                cl->smooth_fails++;
            }
            cl->sm[r] = res.smoothed ? res.sm_err_mean : NAN;
            cl->bt[r] = res.smoothed ? res.bt_err_mean : NAN;
            cl->lin[r] = res.smoothed ? res.lin_err_mean : NAN;
            cell_push_times(cl, &res);
            run_result_free(&res);
        }
        if (!gr->quiet && real != NULL) {
            fprintf(stderr, "[bench] %s: run %zu/%zu done\n", real->meta.scenario, r + 1, gr->runs);
        } else if (!gr->quiet) {
            fprintf(stderr, "[bench] %s sigma_v %.2f sigma_steer %.1f deg: run %zu/%zu done (dead reckoning %.2f m)\n",
                    c->name, c->sigma_v, c->sigma_steer * 180.0 / M_PI, r + 1, gr->runs, dr[r]);
        }
        if (real == NULL) log_free(&g);
    }
    return 0;
}

static const cell_t *find_cell(const cell_t *cells, size_t nc, lslam_filter_kind_t k, unsigned n)
{
    for (size_t i = 0; i < nc; i++) {
        if (cells[i].kind == k && cells[i].particles == n) return &cells[i];
    }
    return NULL;
}

static int parse_filters(const char *s, grid_t *gr)
{
    char buf[256];
    snprintf(buf, sizeof(buf), "%s", s);
    gr->nf = 0;
    for (char *t = strtok(buf, ","); t; t = strtok(NULL, ",")) {
        if (gr->nf >= MAXF || lslam_filter_parse(t, &gr->kinds[gr->nf]) != LSLAM_OK) {
            fprintf(stderr, "lslam bench: --filters: unknown or too many filters at '%s'\n", t);
            return -1;
        }
#if !LSLAM_WITH_PAPER
        if (gr->kinds[gr->nf] == LSLAM_FILTER_LSLAM_PAPER) {
            fprintf(stderr, "lslam bench: this build leaves lslam-paper out (LSLAM_WITH_PAPER=0)\n");
            return -1;
        }
#endif
        gr->nf++;
    }
    return gr->nf ? 0 : -1;
}

static void print_table(FILE *fp, const sim_config_t *c, const grid_t *gr, cell_t *cells, const double *dr)
{
    const size_t nc = gr->nf * gr->np;
    const int rate = c->vehicle.motion == LSLAM_MOTION_RATE;
    fprintf(fp, "\nscenario %s: %zu runs per cell, seeds %llu..%llu; sigma_v %.2f m/s, %s %.2f %s, "
                "laser %.0f m / %.0f deg\n", c->name, gr->runs, (unsigned long long)gr->seed,
            (unsigned long long)(gr->seed + gr->runs - 1), c->sigma_v, rate ? "sigma_omega" : "sigma_steer",
            c->sigma_steer * 180 / M_PI, rate ? "deg/s" : "deg", c->max_range, c->fov * 180 / M_PI);
    fprintf(fp, "dead reckoning: mean position error %.3f m (std over runs %.3f)\n\n", stats_mean(dr, gr->runs),
            stats_std(dr, gr->runs));
    fprintf(fp, "%-12s %4s | %9s %9s %9s | %9s %7s %8s | %9s | %7s | %9s | %9s %6s %6s\n", "filter", "N", "ms median",
            "ms p99", "ms max", "pos err", "std", "head deg", "feat err", "resamp%", "NEES med", "landmarks", "OSPA",
            "assoc%");
    for (size_t i = 0; i < nc; i++) {
        cell_t *cl = &cells[i];
        const stats_times_t t = stats_times(cl->times, cl->n_times);
        fprintf(fp, "%-12s %4u | %9.4f %9.4f %9.4f | %9.3f %7.3f %8.2f | %9.3f | %7.1f | %9.1f | %9.1f %6.3f %6.1f%s\n",
                lslam_filter_name(cl->kind), cl->particles, t.median, t.p99, t.max, stats_mean(cl->err, gr->runs),
                stats_std(cl->err, gr->runs), stats_mean(cl->head, gr->runs), stats_mean(cl->feat, gr->runs), stats_mean(cl->res, gr->runs),
                stats_mean(cl->nees_med, gr->runs), stats_mean(cl->lms, gr->runs), stats_mean(cl->ospa, gr->runs),
                100.0 * stats_mean(cl->assoc, gr->runs), cl->fails ? "  (failures!)" : "");
    }
    fprintf(fp, "(landmarks: in the best map at the end, mean over runs, the map has %zu; OSPA [m]: the map against "
                "the true landmarks observed, c 1 m, p 2; assoc%%: the heaviest particle's observations that went to a "
                "landmark standing for their own - the true landmark most of its observations were, "
                "docs/simulator.md)\n", c->n_lm);
}

static void print_table_real(FILE *fp, const drive_log_t *g, const grid_t *gr, cell_t *cells, const double *dr)
{
    const size_t nc = gr->nf * gr->np;
    fprintf(fp, "\ndataset %s: %zu runs per cell (filter seeds %llu..%llu); errors against GPS at the GPS times\n",
            g->meta.scenario, gr->runs, (unsigned long long)gr->seed, (unsigned long long)(gr->seed + gr->runs - 1));
    fprintf(fp, "dead reckoning: mean position error %.3f m aligned\n\n", stats_mean(dr, gr->runs));
    fprintf(fp, "%-12s %4s | %9s %9s %9s | %9s %7s | %9s | %8s | %7s | %8s", "filter", "N", "ms median", "ms p99",
            "ms max", "aligned", "std", "raw", "map err", "resamp%", "run s");
    if (gr->smooth) fprintf(fp, " | %8s %8s %8s", "lineage", "smoothed", "batch");
    fputc('\n', fp);
    for (size_t i = 0; i < nc; i++) {
        cell_t *cl = &cells[i];
        const stats_times_t t = stats_times(cl->times, cl->n_times);
        fprintf(fp, "%-12s %4u | %9.4f %9.4f %9.4f | %9.3f %7.3f | %9.3f | %8.3f | %7.1f | %8.3f",
                lslam_filter_name(cl->kind), cl->particles, t.median, t.p99, t.max, stats_mean(cl->err, gr->runs),
                stats_std(cl->err, gr->runs), stats_mean(cl->raw, gr->runs), stats_mean(cl->map, gr->runs),
                stats_mean(cl->res, gr->runs), stats_mean(cl->total, gr->runs));
        if (gr->smooth)
            fprintf(fp, " | %8.3f %8.3f %8.3f", stats_mean(cl->lin, gr->runs), stats_mean(cl->sm, gr->runs),
                    stats_mean(cl->bt, gr->runs));
        fprintf(fp, "%s\n", cl->fails ? "  (failures!)" : cl->smooth_fails ? "  (smoothing failures!)" : "");
    }
    fprintf(fp, "(aligned, raw: the online estimate%s)\n",
            gr->smooth ? "; lineage, smoothed, batch: aligned errors of the final best particle's lineage - its own "
                         "filtered positions, through the L-SLAM smoother, and the nonlinear batch reference on its "
                         "association"
                       : "; --smooth adds the smoothers' columns");
}

typedef struct {
    lslam_filter_kind_t a, b;
    unsigned n;
    stats_ratio_t r;
} ratio_row_t;

static size_t compute_ratios(const grid_t *gr, const cell_t *cells, ratio_row_t *rows, size_t cap)
{
    const size_t nc = gr->nf * gr->np;
    size_t k = 0;
    /* L-SLAM (each variant present) against every other filter at the same particle count */
    for (size_t fa = 0; fa < gr->nf; fa++) {
        if (gr->kinds[fa] != LSLAM_FILTER_LSLAM) continue;
        for (size_t fb = 0; fb < gr->nf; fb++) {
            if (fb == fa) continue;
            for (size_t p = 0; p < gr->np && k < cap; p++) {
                const cell_t *A = find_cell(cells, nc, gr->kinds[fa], gr->parts[p]);
                const cell_t *B = find_cell(cells, nc, gr->kinds[fb], gr->parts[p]);
                rows[k].a = A->kind;
                rows[k].b = B->kind;
                rows[k].n = gr->parts[p];
                rows[k].r = stats_paired_ratio(A->err, B->err, gr->runs);
                k++;
            }
        }
    }
    return k;
}

static void print_ratios(FILE *fp, const ratio_row_t *rows, size_t n)
{
    fprintf(fp, "\npaired per-run ratios of the mean position error (geometric mean, 95 %% interval, runs where "
                "the first is better):\n");
    for (size_t i = 0; i < n; i++) {
        fprintf(fp, "  %-6s / %-12s N=%-3u  %.3f  [%.3f, %.3f]  better in %zu/%zu\n", lslam_filter_name(rows[i].a),
                lslam_filter_name(rows[i].b), rows[i].n, rows[i].r.geo_mean, rows[i].r.lo, rows[i].r.hi,
                rows[i].r.a_better, rows[i].r.n);
    }
}

/* iso-accuracy: E* = 1.1 x FastSLAM 2.0's error at its largest N; per filter the smallest N that
 * reaches E* and its time per step */
static double iso_target(const grid_t *gr, const cell_t *cells)
{
    const size_t nc = gr->nf * gr->np;
    unsigned nmax = 0;
    for (size_t p = 0; p < gr->np; p++) nmax = gr->parts[p] > nmax ? gr->parts[p] : nmax;
    const cell_t *c2 = find_cell(cells, nc, LSLAM_FILTER_FASTSLAM2, nmax);
    return c2 ? 1.1 * stats_mean(c2->err, gr->runs) : NAN;
}

static void print_iso(FILE *fp, const grid_t *gr, cell_t *cells)
{
    const size_t nc = gr->nf * gr->np;
    const double E = iso_target(gr, cells);
    if (!isfinite(E)) return;
    fprintf(fp, "\niso-accuracy: E* = 1.1 x FastSLAM 2.0's mean error at its largest N = %.3f m\n", E);
    for (size_t fa = 0; fa < gr->nf; fa++) {
        const cell_t *hit = NULL;
        for (size_t p = 0; p < gr->np && hit == NULL; p++) {
            const cell_t *cl = find_cell(cells, nc, gr->kinds[fa], gr->parts[p]);
            if (stats_mean(cl->err, gr->runs) <= E) hit = cl;
        }
        if (hit == NULL) {
            fprintf(fp, "  %-12s never reaches E* (infinite cost)\n", lslam_filter_name(gr->kinds[fa]));
        } else {
            double *t = malloc((hit->n_times + 1) * sizeof(double));
            memcpy(t, hit->times, hit->n_times * sizeof(double));
            const stats_times_t st = stats_times(t, hit->n_times);
            free(t);
            fprintf(fp, "  %-12s reaches E* with N = %-3u: %.3f m, %.4f ms per step (median)\n",
                    lslam_filter_name(gr->kinds[fa]), hit->particles, stats_mean(hit->err, gr->runs), st.median);
        }
    }
}

/* ', "name": {"mean": m, "std": s[, "per_run": [...]]}' over the runs of a cell */
static void json_err_stats(FILE *fp, const char *name, const double *v, size_t runs, int per_run)
{
    fprintf(fp, ", \"%s\": {\"mean\": ", name);
    json_num(fp, stats_mean(v, runs));
    fputs(", \"std\": ", fp);
    json_num(fp, stats_std(v, runs));
    if (per_run) {
        fputs(", \"per_run\": [", fp);
        for (size_t r = 0; r < runs; r++) {
            if (r) fputs(", ", fp);
            json_num(fp, v[r]);
        }
        fputs("]", fp);
    }
    fputs("}", fp);
}

static void json_cells(FILE *fp, const grid_t *gr, cell_t *cells)
{
    const size_t nc = gr->nf * gr->np;
    fprintf(fp, "\"results\": [");
    for (size_t i = 0; i < nc; i++) {
        cell_t *cl = &cells[i];
        double *t = malloc((cl->n_times + 1) * sizeof(double));
        stats_times_t st = {NAN, NAN, NAN};
        if (t != NULL) {
            memcpy(t, cl->times, cl->n_times * sizeof(double));
            st = stats_times(t, cl->n_times);
            free(t);
        }
        fprintf(fp, "%s\n  {\"filter\": \"%s\", \"particles\": %u, \"time_per_step_ms\": {\"median\": ", i ? "," : "",
                lslam_filter_name(cl->kind), cl->particles);
        json_num(fp, st.median);
        fputs(", \"p99\": ", fp);
        json_num(fp, st.p99);
        fputs(", \"max\": ", fp);
        json_num(fp, st.max);
        fputs("}", fp);
        json_err_stats(fp, "position_error_m", cl->err, gr->runs, 1);
        fputs(", \"feature_error_m\": {\"mean\": ", fp);
        json_num(fp, stats_mean(cl->feat, gr->runs));
        fputs("}, \"resample_pct\": ", fp);
        json_num(fp, stats_mean(cl->res, gr->runs));
        fputs(", \"landmarks\": ", fp);
        json_num(fp, stats_mean(cl->lms, gr->runs));
        fputs(", \"map_ospa_m\": ", fp);
        json_num(fp, stats_mean(cl->ospa, gr->runs));
        fputs(", \"association_right\": ", fp);
        json_num(fp, stats_mean(cl->assoc, gr->runs));
        fputs(", \"nees_position\": ", fp);
        json_num(fp, stats_mean(cl->nees, gr->runs));
        fputs(", \"heading_error_deg\": ", fp);
        json_num(fp, stats_mean(cl->head, gr->runs));
        fputs(", \"nees_position_median\": ", fp);
        json_num(fp, stats_mean(cl->nees_med, gr->runs));
        fputs(", \"total_time_s\": ", fp);
        json_num(fp, stats_mean(cl->total, gr->runs));
        if (isfinite(stats_mean(cl->raw, gr->runs))) {
            json_err_stats(fp, "position_error_raw_m", cl->raw, gr->runs, 0);
        }
        if (isfinite(stats_mean(cl->map, gr->runs))) {
            fputs(", \"map_error_m\": {\"mean\": ", fp);
            json_num(fp, stats_mean(cl->map, gr->runs));
            fputs("}", fp);
        }
        if (isfinite(stats_mean(cl->sm, gr->runs))) {
            json_err_stats(fp, "smoothed_position_error_m", cl->sm, gr->runs, 0);
            json_err_stats(fp, "lineage_position_error_m", cl->lin, gr->runs, 0);
            json_err_stats(fp, "batch_position_error_m", cl->bt, gr->runs, 1);
        }
        fprintf(fp, ", \"failures\": %zu, \"smoothing_failures\": %zu}", cl->fails, cl->smooth_fails);
    }
    fputs("]", fp);
}

static int run_sweep(const sim_config_t *base, grid_t *gr, const cli_vals_t *v, lslam_filter_t *f)
{
    double sv[8] = {0.1, 0.3, 0.7, 1.0};
    double ss[8] = {0.5, 1.0, 3.0};
    size_t nv = 4;
    size_t ns = 3;
    const char *s;
    if ((s = cli_get(v, k_opts, NK, "sweep-v")) && cli_f64_list("bench", "sweep-v", s, 0.0, 1e6, sv, 8, &nv)) return 2;
    if ((s = cli_get(v, k_opts, NK, "sweep-steer-deg")) && cli_f64_list("bench", "sweep-steer-deg", s, 0.0, 1e6, ss, 8, &ns))
        return 2;
    gr->nf = 2;
    gr->kinds[0] = LSLAM_FILTER_LSLAM;
    gr->kinds[1] = LSLAM_FILTER_FASTSLAM1;
    if (!cli_has(v, k_opts, NK, "particles")) {
        gr->np = 2;
        gr->parts[0] = 4;
        gr->parts[1] = 40;
    }
    const size_t ncell = nv * ns * gr->np;
    stats_ratio_t *rat = calloc(ncell, sizeof(*rat));
    double *el = calloc(ncell, sizeof(double));
    double *ef = calloc(ncell, sizeof(double));
    double *drm = calloc(nv * ns, sizeof(double));
    double *dr = calloc(gr->runs, sizeof(double));
    cell_t cells[MAXF * MAXN];
    if (!rat || !el || !ef || !drm || !dr) return 1;
    for (size_t i = 0; i < nv; i++) {
        for (size_t j = 0; j < ns; j++) {
            sim_config_t c = *base;
            c.sigma_v = sv[i];
            c.sigma_steer = ss[j] * M_PI / 180.0;
            if (bench_grid(&c, NULL, gr, v, cells, dr, f) != 0) return 1;
            drm[i * ns + j] = stats_mean(dr, gr->runs);
            for (size_t p = 0; p < gr->np; p++) {
                const cell_t *A = find_cell(cells, 2 * gr->np, LSLAM_FILTER_LSLAM, gr->parts[p]);
                const cell_t *B = find_cell(cells, 2 * gr->np, LSLAM_FILTER_FASTSLAM1, gr->parts[p]);
                const size_t k = (p * nv + i) * ns + j;
                rat[k] = stats_paired_ratio(A->err, B->err, gr->runs);
                el[k] = stats_mean(A->err, gr->runs);
                ef[k] = stats_mean(B->err, gr->runs);
            }
            cells_free(cells, 2 * gr->np);
        }
    }
    printf("\nsweep on %s: L-SLAM / FastSLAM 1.0 mean position error, paired per-run ratio (geometric mean "
           "[95 %% interval]), %zu runs per cell\n", base->name, gr->runs);
    for (size_t p = 0; p < gr->np; p++) {
        printf("\nN = %u particles\n%-14s", gr->parts[p], "sigma_v \\ steer");
        for (size_t j = 0; j < ns; j++) printf(" | %-30.1f", ss[j]);
        printf("\n");
        for (size_t i = 0; i < nv; i++) {
            printf("%-8.2f m/s    ", sv[i]);
            for (size_t j = 0; j < ns; j++) {
                const size_t k = (p * nv + i) * ns + j;
                char cell[64];
                snprintf(cell, sizeof(cell), "%.2f [%.2f,%.2f] %.2f/%.2f m", rat[k].geo_mean, rat[k].lo, rat[k].hi,
                         el[k], ef[k]);
                printf(" | %-30s", cell);
            }
            printf("\n");
        }
    }
    printf("(cells: ratio [interval] L-SLAM error / FastSLAM 1.0 error; dead reckoning per cell:");
    for (size_t i = 0; i < nv * ns; i++) printf(" %.2f", drm[i]);
    printf(" m)\n");
    const char *pp = cli_get(v, k_opts, NK, "plot");
    if (pp) {
        char rl[8][32];
        char cl[8][32];
        const char *rows[8];
        const char *cols[8];
        for (size_t i = 0; i < nv; i++) {
            snprintf(rl[i], sizeof(rl[i]), "sigma_v %.2f m/s", sv[i]);
            rows[i] = rl[i];
        }
        for (size_t j = 0; j < ns; j++) {
            snprintf(cl[j], sizeof(cl[j]), "steer %.1f deg", ss[j]);
            cols[j] = cl[j];
        }
        for (size_t p = 0; p < gr->np; p++) {
            char file[4096];
            char title[256];
            snprintf(file, sizeof(file), "%s-N%u.svg", pp, gr->parts[p]);
            snprintf(title, sizeof(title), "%s: L-SLAM / FastSLAM 1.0 position error, N = %u, %zu runs per cell",
                     base->name, gr->parts[p], gr->runs);
            double vals[64], lo[64], hi[64];
            for (size_t i = 0; i < nv * ns; i++) {
                vals[i] = rat[p * nv * ns + i].geo_mean;
                lo[i] = rat[p * nv * ns + i].lo;
                hi[i] = rat[p * nv * ns + i].hi;
            }
            if (svg_heatmap(file, title, rows, nv, cols, ns, vals, lo, hi,
                            "green: L-SLAM better, red: FastSLAM 1.0 better (each cell: the ratio's geometric mean; "
                            "grey with its 95 % interval: a cell whose interval holds 1 - no side shown)") == 0)
                printf("picture: %s\n", file);
        }
    }
    const char *jf = cli_get(v, k_opts, NK, "json");
    if (jf) {
        FILE *fp = fopen(jf, "w");
        if (fp == NULL) {
            fprintf(stderr, "lslam bench: cannot write %s: %s\n", jf, strerror(errno));
            return 1;
        }
        fprintf(fp, "{\"scenario\": \"%s\", \"runs\": %zu, \"seed\": %llu, \"sweep\": [", base->name, gr->runs,
                (unsigned long long)gr->seed);
        int first = 1;
        for (size_t p = 0; p < gr->np; p++) {
            for (size_t i = 0; i < nv; i++) {
                for (size_t j = 0; j < ns; j++) {
                    const size_t k = (p * nv + i) * ns + j;
                    fprintf(fp, "%s\n  {\"particles\": %u, \"sigma_v\": %g, \"sigma_steer_deg\": %g, \"ratio\": ",
                            first ? "" : ",", gr->parts[p], sv[i], ss[j]);
                    json_num(fp, rat[k].geo_mean);
                    fputs(", \"ci95\": [", fp);
                    json_num(fp, rat[k].lo);
                    fputs(", ", fp);
                    json_num(fp, rat[k].hi);
                    fprintf(fp, "], \"lslam_better_runs\": %zu, \"lslam_error_m\": ", rat[k].a_better);
                    json_num(fp, el[k]);
                    fputs(", \"fastslam1_error_m\": ", fp);
                    json_num(fp, ef[k]);
                    fputs(", \"dead_reckoning_error_m\": ", fp);
                    json_num(fp, drm[i * ns + j]);
                    fputs("}", fp);
                    first = 0;
                }
            }
        }
        fputs("]}\n", fp);
        fclose(fp);
    }
    free(rat);
    free(el);
    free(ef);
    free(drm);
    free(dr);
    return 0;
}

int cmd_bench(int argc, char **argv)
{
    cli_vals_t v;
    const int rc = cli_parse(argc, argv, "bench", "[options]", k_opts, NK, &v);
    if (rc != 0) return rc > 0 ? 0 : 2;
    if (v.n_pos != 0) {
        fprintf(stderr, "lslam bench: unexpected argument '%s'\n", v.pos[0]);
        return 2;
    }
    if (bench3_is(cli_get(&v, k_opts, NK, "scenario"))) {
        return bench3_main(cli_get(&v, k_opts, NK, "scenario"), &v, k_opts, NK);
    }
    grid_t gr;
    memset(&gr, 0, sizeof(gr));
    gr.runs = 20;
    gr.seed = 1;
    gr.quiet = cli_has(&v, k_opts, NK, "quiet");
    gr.smooth = cli_has(&v, k_opts, NK, "smooth") || cli_has(&v, k_opts, NK, "batch-noise");
    const char *s;
    if (parse_filters((s = cli_get(&v, k_opts, NK, "filters")) ? s :
#if LSLAM_WITH_PAPER
                      "lslam,lslam-exact,lslam-paper,fastslam1,fastslam2",
#else
                      "lslam,lslam-exact,fastslam1,fastslam2",
#endif
                      &gr) != 0)
        return 2;
    uint64_t tmp[MAXN];
    size_t n = 0;
    if (cli_u64_list("bench", "particles", (s = cli_get(&v, k_opts, NK, "particles")) ? s : "4,10,20,40", 1,
                     LSLAM_MAX_PARTICLES, tmp, MAXN, &n) != 0)
        return 2;
    gr.np = n;
    for (size_t i = 0; i < n; i++) gr.parts[i] = (unsigned)tmp[i];
    uint64_t u;
    if ((s = cli_get(&v, k_opts, NK, "runs"))) {
        if (cli_u64("bench", "runs", s, 1, 10000, &u) != 0) return 2;
        gr.runs = u;
    }
    if ((s = cli_get(&v, k_opts, NK, "seed"))) {
        if (cli_u64("bench", "seed", s, 0, UINT64_MAX / 2, &u) != 0) return 2;
        gr.seed = u;
    }
    { /* tuning and smoothing options are checked before any data is read */
        run_opts_t o;
        memset(&o, 0, sizeof(o));
        lslam_params_default(&o.prm, LSLAM_FILTER_LSLAM);
        if (apply_tuning("bench", &v, k_opts, NK, &o.prm) != 0 || apply_smooth("bench", &v, k_opts, NK, &o) != 0)
            return 2;
    }
    sim_config_t c;
    char err[512];
    const char *sc = cli_get(&v, k_opts, NK, "scenario");
    drive_log_t real;
    int have_real = 0;
    if (dataset_is(sc)) {
        if (cli_has(&v, k_opts, NK, "sweep")) {
            fprintf(stderr, "lslam bench: --sweep needs a simulated scenario\n");
            return 2;
        }
        for (size_t i = 0; sim_drive_opt_names[i] != NULL; i++) {
            if (cli_get(&v, k_opts, NK, sim_drive_opt_names[i]) != NULL) {
                fprintf(stderr, "lslam bench: --%s applies to a simulated drive, not to the dataset %s\n",
                        sim_drive_opt_names[i], sc);
                return 2;
            }
        }
        dataset_info_t info;
        const int lrc = load_dataset("bench", sc, &v, k_opts, NK, &real, &info);
        if (lrc != 0) return lrc == -2 ? 2 : 1;
        print_dataset_info(stdout, sc, &info);
        have_real = 1;
        sc = "planar-paper"; /* c below is unused for a dataset, but kept valid */
    }
    if (sim_scenario(sc ? sc : "planar-paper", cli_get(&v, k_opts, NK, "map"), cli_get(&v, k_opts, NK, "data"), &c,
                     err, sizeof(err)) != 0) {
        fprintf(stderr, "lslam bench: %s\n", err);
        return 2;
    }
    if (apply_sim_drive("bench", &v, k_opts, NK, &c) != 0) {
        sim_config_free(&c);
        if (have_real) log_free(&real);
        return 2;
    }
    lslam_filter_t *f = filter_alloc();
    if (f == NULL) return 1;
    int ret = 0;
    if (cli_has(&v, k_opts, NK, "sweep")) {
        ret = run_sweep(&c, &gr, &v, f);
        free(f);
        sim_config_free(&c);
        return ret;
    }
    cell_t cells[MAXF * MAXN];
    double *dr = calloc(gr.runs, sizeof(double));
    if (dr == NULL || bench_grid(&c, have_real ? &real : NULL, &gr, &v, cells, dr, f) != 0) {
        free(f);
        free(dr);
        if (have_real) log_free(&real);
        return 1;
    }
    if (have_real)
        print_table_real(stdout, &real, &gr, cells, dr);
    else
        print_table(stdout, &c, &gr, cells, dr);
    ratio_row_t rows[64];
    const size_t nr = compute_ratios(&gr, cells, rows, 64);
    print_ratios(stdout, rows, nr);
    print_iso(stdout, &gr, cells);
    const char *jf = cli_get(&v, k_opts, NK, "json");
    if (jf) {
        FILE *fp = fopen(jf, "w");
        if (fp == NULL) {
            fprintf(stderr, "lslam bench: cannot write %s: %s\n", jf, strerror(errno));
            ret = 1;
        } else {
            char host[256] = "unknown";
            (void)gethostname(host, sizeof(host) - 1);
            fprintf(fp, "{\"scenario\": \"%s\", \"runs\": %zu, \"seed\": %llu, \"host\": \"%s\", \"sigma_v\": %g, "
                        "\"sigma_steer_deg\": %g,\n \"dead_reckoning_error_m\": {\"mean\": ",
                    have_real ? real.meta.scenario : c.name, gr.runs,
                    (unsigned long long)gr.seed, host, have_real ? real.meta.sigma_v : c.sigma_v,
                    (have_real ? real.meta.sigma_steer : c.sigma_steer) * 180 / M_PI);
            json_num(fp, stats_mean(dr, gr.runs));
            fputs(", \"std\": ", fp);
            json_num(fp, stats_std(dr, gr.runs));
            fputs("},\n ", fp);
            json_cells(fp, &gr, cells);
            fputs(",\n \"ratios\": [", fp);
            for (size_t i = 0; i < nr; i++) {
                fprintf(fp, "%s\n  {\"a\": \"%s\", \"b\": \"%s\", \"particles\": %u, \"geo_mean\": ", i ? "," : "",
                        lslam_filter_name(rows[i].a), lslam_filter_name(rows[i].b), rows[i].n);
                json_num(fp, rows[i].r.geo_mean);
                fputs(", \"ci95\": [", fp);
                json_num(fp, rows[i].r.lo);
                fputs(", ", fp);
                json_num(fp, rows[i].r.hi);
                fprintf(fp, "], \"a_better_runs\": %zu, \"runs\": %zu}", rows[i].r.a_better, rows[i].r.n);
            }
            fputs("],\n \"iso_accuracy_target_m\": ", fp);
            json_num(fp, iso_target(&gr, cells));
            fputs("}\n", fp);
            fclose(fp);
        }
    }
    for (size_t i = 0; i < gr.nf * gr.np; i++) {
        if (cells[i].exact_bad > 0u) {
            char what[96];
            snprintf(what, sizeof(what), "%s at %u particles", have_real ? real.meta.scenario : c.name,
                     cells[i].particles);
            ret = exact_refuse("bench", 2, what, cells[i].exact_lost, cells[i].exact_bad, gr.runs);
        }
    }
    cells_free(cells, gr.nf * gr.np);
    free(dr);
    free(f);
    sim_config_free(&c);
    if (have_real) log_free(&real);
    return ret;
}
