/* lslam bench on the 6-DoF drives (bench3.h). */
#include "bench3.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "common.h"
#include "conf.h"
#include "drive3.h"
#include "sim3.h"
#include "starry.h"
#include "stats.h"

#define MAXF 4
#define MAXN 8

int bench3_is(const char *scenario)
{
    return scenario != NULL && (sim3_is(scenario) || strcmp(scenario, "starry-night") == 0);
}

typedef struct {
    double *err, *fin, *loop, *rot, *res, *med, *p99, *nees, *lms, *ospa;
    double *right, *copies, *falses; /* the association against the truth, the map's copies and false landmarks */
    size_t exact_bad;    /* lslam-exact: runs where it was not exact (a landmark without a dense slot) */
    uint32_t exact_lost; /* ... and the most landmarks it could not hold in one run */
} cell3_t;

static const char *const k_names[] = {"lslam", "lslam-exact", "fastslam1", "fastslam2"};
static const lslam_filter_kind_t k_variants[] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_EXACT, LSLAM_FILTER_FASTSLAM1, LSLAM_FILTER_FASTSLAM2};
#define NFILT 4

static int parse_filters3(const char *s, int *fi, size_t *nf)
{
    *nf = 0;
    char buf[256];
    snprintf(buf, sizeof(buf), "%s", s);
    for (char *tok = strtok(buf, ","); tok != NULL; tok = strtok(NULL, ",")) {
        int k = -1;
        for (int i = 0; i < NFILT; i++)
            if (strcmp(tok, k_names[i]) == 0) k = i;
        if (k < 0 || *nf >= MAXF) {
            fprintf(stderr, "lslam bench: --filters: the 6-DoF filters built so far: lslam, lslam-exact, fastslam1, fastslam2 ('%s')\n", tok);
            return -1;
        }
        fi[(*nf)++] = k;
    }
    return *nf > 0 ? 0 : -1;
}

static double mean_ci(const double *v, size_t n, double *ci)
{
    const double m = stats_mean(v, n);
    *ci = n > 1 ? stats_t95(n - 1) * stats_std(v, n) / sqrt((double)n) : 0.0;
    return m;
}

int bench3_main(const char *sc, const cli_vals_t *v, const cli_opt_t *spec, size_t nspec)
{
    sim3_impair_t imp; /* a simulation's impairments; a recorded drive takes none */
    memset(&imp, 0, sizeof(imp));
    if (sim3_is(sc)) {
        if (apply_sim3_drive("bench", v, spec, nspec, sc, &imp) != 0) return 2;
    } else {
        for (size_t i = 0; sim_drive_opt_names[i] != NULL; i++) {
            if (cli_get(v, spec, nspec, sim_drive_opt_names[i]) != NULL) {
                fprintf(stderr, "lslam bench: --%s does not apply to %s (a simulator's option)\n", sim_drive_opt_names[i], sc);
                return 2;
            }
        }
    }
    static const char *const planar_only[] = {"map", "sweep", "sweep-v", "sweep-steer-deg",
                                              "plot", "smooth", "batch-noise",
                                              "ci-split", "slip", "weigh-ignored",
                                              "cond"};
    for (size_t i = 0; i < sizeof(planar_only) / sizeof(planar_only[0]); i++) {
        if (cli_has(v, spec, nspec, planar_only[i]) || cli_get(v, spec, nspec, planar_only[i]) != NULL) {
            fprintf(stderr, "lslam bench: --%s does not apply to %s (a planar option)\n", planar_only[i], sc);
            return 2;
        }
    }
    lslam3_params_t checked; /* the 6-DoF tuning options checked before anything is allocated */
    lslam3_params_default(&checked);
    if (apply_tuning3("bench", v, spec, nspec, &checked) != 0) return 2;
    int fi[MAXF];
    size_t nf = 0;
    const char *s = cli_get(v, spec, nspec, "filters");
    const int default_filters = s == NULL;
    if (parse_filters3(s ? s : "lslam,lslam-exact,fastslam1,fastslam2", fi, &nf) != 0) return 2;
    uint64_t parts[MAXN];
    size_t np = 0;
    if (cli_u64_list("bench", "particles", (s = cli_get(v, spec, nspec, "particles")) ? s : "4,10,20,40", 1,
                     LSLAM_MAX_PARTICLES, parts, MAXN, &np) != 0)
        return 2;
    uint64_t runs = 20, seed = 1;
    if ((s = cli_get(v, spec, nspec, "runs")) && cli_u64("bench", "runs", s, 1, 10000, &runs) != 0) return 2;
    if ((s = cli_get(v, spec, nspec, "seed")) && cli_u64("bench", "seed", s, 0, UINT64_MAX / 2, &seed) != 0) return 2;
    const int known = cli_has(v, spec, nspec, "known-assoc");
    uint64_t proposal = 1; /* the filter's default */
    if ((s = cli_get(v, spec, nspec, "proposal")) && cli_u64("bench", "proposal", s, 0, 1, &proposal) != 0) return 2;
    const int quiet = cli_has(v, spec, nspec, "quiet");
    const int is_sim = sim3_is(sc);
    char err[1024];
    starry_t sn;
    memset(&sn, 0, sizeof(sn));
    if (!is_sim) {
        const char *root = cli_get(v, spec, nspec, "data");
        if (starry_read(root ? root : conf_data_root(), &sn, err, sizeof(err)) != 0) {
            fprintf(stderr, "lslam bench: %s\n", err);
            return 1;
        }
    }
    if (default_filters) { /* the default list: lslam-exact only where its slots can hold the true map */
        size_t n_lm = sn.d.n_lm;
        if (is_sim) {
            drive3_t peek;
            sim3_config_t pc;
            sim3_info_t pi;
            memset(&peek, 0, sizeof(peek));
            if (sim3_make(sc, seed, &peek, &pc, &pi, err, sizeof(err)) != 0) {
                fprintf(stderr, "lslam bench: %s\n", err);
                starry_free(&sn);
                return 1;
            }
            n_lm = peek.n_lm;
            drive3_free(&peek);
        }
        if (n_lm > (size_t)LSLAM3_MAX_ACTIVE) {
            fprintf(stderr, "lslam bench: lslam-exact left out: %s has %zu landmarks and its %d dense slots "
                            "(LSLAM3_MAX_ACTIVE of this build) cannot hold them; 'make exact' builds a tool with room\n",
                    sc, n_lm, LSLAM3_MAX_ACTIVE);
            size_t w = 0;
            for (size_t a = 0; a < nf; a++)
                if (k_variants[fi[a]] != LSLAM_FILTER_LSLAM_EXACT) fi[w++] = fi[a];
            nf = w;
        }
    }
    const size_t ncell = nf * np;
    cell3_t *cells = calloc(ncell, sizeof(*cells));
    double *dr = calloc(runs, sizeof(double)), *drf = calloc(runs, sizeof(double)), *drr = calloc(runs, sizeof(double));
    int ok = cells != NULL && dr != NULL && drf != NULL && drr != NULL;
    for (size_t c = 0; c < ncell && ok; c++) {
        double **f[] = {&cells[c].err, &cells[c].fin, &cells[c].loop, &cells[c].rot, &cells[c].res, &cells[c].med,
                        &cells[c].p99, &cells[c].nees, &cells[c].lms, &cells[c].ospa,
                        &cells[c].right, &cells[c].copies, &cells[c].falses};
        for (size_t j = 0; j < 13; j++) ok = ok && (*f[j] = calloc(runs, sizeof(double))) != NULL;
    }
    int rc = ok ? 0 : 1;
    if (!ok) fprintf(stderr, "lslam bench: out of memory\n");
    int has_loop = 0;
    uint32_t true_lm = 0; /* observed true landmarks of the last drive (every run's drive has its own) */
    for (uint64_t r = 0; r < runs && rc == 0; r++) {
        drive3_t sim;
        memset(&sim, 0, sizeof(sim));
        const drive3_t *d = &sn.d;
        lslam3_params_t prm;
        if (is_sim) {
            sim3_config_t cfg;
            sim3_info_t info;
            if (sim3_make_impaired(sc, seed + r, &imp, &sim, &cfg, &info, err, sizeof(err)) != 0) {
                fprintf(stderr, "lslam bench: %s\n", err);
                rc = 1;
                break;
            }
            sim3_params(&cfg, &prm);
            d = &sim;
        } else {
            starry_params(&sn, &prm);
        }
        has_loop = d->loop_step != DRIVE3_NO_LOOP;
        prm.known_association = (uint8_t)known;
        prm.rotation_proposal = (uint8_t)proposal;
        (void)apply_tuning3("bench", v, spec, nspec, &prm); /* checked above */
        for (size_t a = 0; a < nf && rc == 0; a++) {
            for (size_t b = 0; b < np && rc == 0; b++) {
                prm.kind = k_variants[fi[a]];
                prm.n_particles = (uint16_t)parts[b];
                drive3_result_t res;
                if (drive3_run(d, &prm, seed + r, NULL, &res, err, sizeof(err)) != 0) {
                    fprintf(stderr, "lslam bench: %s, run %llu: %s\n", sc, (unsigned long long)r, err);
                    rc = 1;
                    break;
                }
                cell3_t *c = &cells[a * np + b];
                const uint32_t lost = exact_lost(prm.kind, res.pool_full, 0u);
                if (lost > 0u) {
                    c->exact_bad++;
                    if (lost > c->exact_lost) c->exact_lost = lost;
                }
                c->err[r] = res.pos_err_mean;
                c->fin[r] = res.pos_err_final;
                c->loop[r] = res.loop_closure_error_m;
                c->rot[r] = res.rot_err_mean_deg;
                c->res[r] = res.resample_share;
                c->med[r] = res.ms_median;
                c->p99[r] = res.ms_p99;
                c->nees[r] = res.nees_median;
                c->lms[r] = (double)res.landmarks;
                c->ospa[r] = res.map_ospa_m;
                c->right[r] = res.assoc.right;
                c->copies[r] = (double)res.assoc.copies;
                c->falses[r] = (double)res.assoc.false_lm;
                if (res.true_landmarks > 0u) true_lm = res.true_landmarks;
                dr[r] = res.dr_pos_err_mean;
                drf[r] = res.dr_pos_err_final;
                drr[r] = res.dr_rot_err_mean_deg;
            }
        }
        drive3_free(&sim);
        if (!quiet && rc == 0) fprintf(stderr, "[bench] %s: run %llu/%llu done\n", sc, (unsigned long long)(r + 1),
                                       (unsigned long long)runs);
    }
    if (rc == 0) {
        printf("\nscenario %s: %llu runs per cell, seeds %llu..%llu; %s association; errors against the truth, "
               "mean over the runs with its 95 %% interval%s\n", sc, (unsigned long long)runs, (unsigned long long)seed,
               (unsigned long long)(seed + runs - 1), known ? "known" : "unknown",
               proposal ? "; L-SLAM with the rotation proposal" : "; L-SLAM drawing the rotation from the motion model");
        double ci;
        const double drm = mean_ci(dr, runs, &ci);
        printf("  %-16s        position %.3f +- %.3f m, final %.3f m, rotation %.2f deg\n", "dead reckoning", drm, ci,
               stats_mean(drf, runs), stats_mean(drr, runs));
        if (true_lm > 0u)
            printf("  landmarks: in the heaviest particle's map at the end, for %u true ones observed (the last run's "
                   "drive); OSPA [m]: that map against them, c 1 m, p 2; copies / false: its landmarks standing for "
                   "a true one mapped before / for false detections; right: its association at every scan, the share "
                   "of the observations on a landmark standing for their own (docs/simulator.md)\n", (unsigned)true_lm);
        printf("  %-12s %4s  %-20s %-8s %-8s %-9s %-8s %-9s %-6s %-13s %-7s %-10s %s\n", "filter", "N", "position [m]",
               "final", has_loop ? "loop" : "", "rot [deg]", "NEES med", "landmarks", "OSPA", "copies/false", "right",
               "resampling", "ms/step median (p99)");
        for (size_t a = 0; a < nf; a++) {
            for (size_t b = 0; b < np; b++) {
                cell3_t *c = &cells[a * np + b];
                const double m = mean_ci(c->err, runs, &ci);
                char loop[32] = "";
                if (has_loop) snprintf(loop, sizeof(loop), "%.3f", stats_mean(c->loop, runs));
                double p99max = 0;
                for (uint64_t r = 0; r < runs; r++) p99max = fmax(p99max, c->p99[r]);
                char cf[32] = "-", rt[16] = "-";
                if (true_lm > 0u) {
                    snprintf(cf, sizeof(cf), "%.1f/%.1f", stats_mean(c->copies, runs), stats_mean(c->falses, runs));
                    snprintf(rt, sizeof(rt), "%.3f", stats_mean(c->right, runs));
                }
                printf("  %-12s %4llu  %.3f +- %.3f      %-8.3f %-8s %-9.2f %-8.3g %-9.1f %-6.3f %-13s %-7s %-10.2f %.3f (%.3f)\n",
                       k_names[fi[a]], (unsigned long long)parts[b], m, ci, stats_mean(c->fin, runs), loop,
                       stats_mean(c->rot, runs), stats_mean(c->nees, runs), stats_mean(c->lms, runs),
                       stats_mean(c->ospa, runs), cf, rt, stats_mean(c->res, runs), stats_mean(c->med, runs), p99max);
            }
        }
        /* paired per-run ratios against the first filter, at each N */
        if (nf > 1) {
            printf("\npaired per-run ratios of the mean position error against %s (geometric mean, 95 %% interval, "
                   "runs where %s is better); resampling shares' ratio of means:\n", k_names[fi[0]], k_names[fi[0]]);
            for (size_t b = 0; b < np; b++) {
                for (size_t a = 1; a < nf; a++) {
                    const cell3_t *A = &cells[b], *B = &cells[a * np + b];
                    const stats_ratio_t rr = stats_paired_ratio(A->err, B->err, runs);
                    const double rb = stats_mean(B->res, runs);
                    printf("  %s / %-11s N=%-3llu  %.3f  [%.3f, %.3f]  better in %zu/%zu;  resampling %.2f\n",
                           k_names[fi[0]], k_names[fi[a]], (unsigned long long)parts[b], rr.geo_mean, rr.lo, rr.hi,
                           rr.a_better, rr.n, rb > 0 ? stats_mean(A->res, runs) / rb : NAN);
                }
            }
        }
        /* iso-accuracy: E* = 1.1 x FastSLAM 2.0's error at 40 particles (its largest N below that
         * when 40 is not run); per filter the fewest particles reaching E* and their time per step */
        int i2 = -1;
        for (size_t a = 0; a < nf; a++)
            if (k_variants[fi[a]] == LSLAM_FILTER_FASTSLAM2) i2 = (int)a;
        if (i2 >= 0) {
            size_t b40 = 0;
            for (size_t b = 0; b < np; b++)
                if (parts[b] <= 40 && parts[b] >= parts[b40]) b40 = b;
            const double target = 1.1 * stats_mean(cells[(size_t)i2 * np + b40].err, runs);
            printf("\niso-accuracy: E* = 1.1 x fastslam2's error at N = %llu = %.3f m\n", (unsigned long long)parts[b40],
                   target);
            for (size_t a = 0; a < nf; a++) {
                size_t best = np;
                for (size_t b = 0; b < np && best == np; b++)
                    if (stats_mean(cells[a * np + b].err, runs) <= target) best = b;
                if (best == np) {
                    printf("  %-12s does not reach E* with up to %llu particles\n", k_names[fi[a]],
                           (unsigned long long)parts[np - 1]);
                } else {
                    printf("  %-12s N = %-3llu  %.3f m  %.3f ms/step (median)\n", k_names[fi[a]],
                           (unsigned long long)parts[best], stats_mean(cells[a * np + best].err, runs),
                           stats_mean(cells[a * np + best].med, runs));
                }
            }
        }
        const char *json = cli_get(v, spec, nspec, "json");
        if (json != NULL) {
            FILE *fp = fopen(json, "w");
            if (fp == NULL) {
                fprintf(stderr, "lslam bench: cannot write %s\n", json);
                rc = 1;
            } else {
                char host[256] = "unknown";
                (void)gethostname(host, sizeof(host) - 1);
                fprintf(fp, "{\"scenario\": \"%s\", \"runs\": %llu, \"seed\": %llu, \"host\": \"%s\", "
                            "\"known_association\": %s,\n \"dead_reckoning\": {\"position_error_m\": %.6f, "
                            "\"final_m\": %.6f, \"rotation_error_deg\": %.6f},\n \"cells\": [",
                        sc, (unsigned long long)runs, (unsigned long long)seed, host, known ? "true" : "false", drm,
                        stats_mean(drf, runs), stats_mean(drr, runs));
                for (size_t a = 0; a < nf; a++) {
                    for (size_t b = 0; b < np; b++) {
                        cell3_t *c = &cells[a * np + b];
                        const double m = mean_ci(c->err, runs, &ci);
                        char loop[64] = "";
                        if (has_loop) snprintf(loop, sizeof(loop), ", \"loop_closure_error_m\": %.6f", stats_mean(c->loop, runs));
                        fprintf(fp, "%s\n  {\"filter\": \"%s\", \"particles\": %llu, \"position_error_m\": {\"mean\": %.6f, "
                                    "\"ci95\": %.6f, \"final\": %.6f, \"per_run\": [",
                                a + b > 0 ? "," : "", k_names[fi[a]], (unsigned long long)parts[b], m, ci,
                                stats_mean(c->fin, runs));
                        for (uint64_t r = 0; r < runs; r++) {
                            if (r) fputs(", ", fp);
                            json_num(fp, c->err[r]);
                        }
                        fprintf(fp, "]}%s, \"rotation_error_deg\": %.6f, \"nees_position_median\": %.6f, \"landmarks\": %.6f, "
                                    "\"map_ospa_m\": %.6f, \"map_copies\": %.6f, \"map_false\": %.6f, \"resample_share\": %.6f, "
                                    "\"time_per_step_ms\": {\"median\": %.6f}",
                                loop, stats_mean(c->rot, runs), stats_mean(c->nees, runs), stats_mean(c->lms, runs),
                                stats_mean(c->ospa, runs), stats_mean(c->copies, runs), stats_mean(c->falses, runs),
                                stats_mean(c->res, runs), stats_mean(c->med, runs));
                        if (true_lm > 0u) {
                            fputs(", \"association_right\": ", fp);
                            json_num(fp, stats_mean(c->right, runs));
                        }
                        fputc('}', fp);
                    }
                }
                fprintf(fp, "\n ]}\n");
                if (fclose(fp) != 0) rc = 1;
            }
        }
    }
    for (size_t c = 0; cells != NULL && c < ncell && rc == 0; c++) {
        if (cells[c].exact_bad > 0u) {
            char what[96];
            snprintf(what, sizeof(what), "%s at %llu particles", sc, (unsigned long long)parts[c % np]);
            rc = exact_refuse("bench", 6, what, cells[c].exact_lost, cells[c].exact_bad, runs);
        }
    }
    for (size_t c = 0; cells != NULL && c < ncell; c++) {
        free(cells[c].err);
        free(cells[c].fin);
        free(cells[c].loop);
        free(cells[c].rot);
        free(cells[c].res);
        free(cells[c].med);
        free(cells[c].p99);
        free(cells[c].nees);
        free(cells[c].lms);
        free(cells[c].ospa);
        free(cells[c].right);
        free(cells[c].copies);
        free(cells[c].falses);
    }
    free(cells);
    free(dr);
    free(drf);
    free(drr);
    starry_free(&sn);
    return rc;
}
