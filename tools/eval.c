#include "eval.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lslam/types.h"

#include "align.h"
#include "ospa.h"
#include "stats.h"

int eval_path_gps(const log_fix_t *gps, size_t n_gps, const int64_t *t, const double (*xy)[3], size_t n,
                  int64_t max_gap_us, eval_path_t *e)
{
    e->n = 0;
    e->left_out = 0;
    e->raw_mean = e->raw_max = e->raw_final = e->raw_settled_s = NAN;
    e->aligned_mean = e->aligned_max = e->aligned_final = NAN;
    e->aligned_std = e->aligned_median = e->aligned_p90 = NAN;
    if (n < 2) return -1;
    double *src = malloc((n_gps + 1) * 2 * sizeof(double));
    double *dst = malloc((n_gps + 1) * 2 * sizeof(double));
    int64_t *ft = malloc((n_gps + 1) * sizeof(int64_t)); /* the fixes' times */
    if (src == NULL || dst == NULL || ft == NULL) {
        free(src);
        free(dst);
        free(ft);
        return -1;
    }
    size_t m = 0;
    size_t k = 0;
    for (size_t i = 0; i < n_gps; i++) {
        const log_fix_t *g = &gps[i];
        if (!g->valid || g->t_us < t[0] || g->t_us > t[n - 1]) continue;
        while (k + 2 < n && t[k + 1] < g->t_us) k++;
        if (t[k + 1] - t[k] > max_gap_us && g->t_us != t[k] && g->t_us != t[k + 1]) { /* inside a gap */
            e->left_out++;
            continue;
        }
        const double span = (double)(t[k + 1] - t[k]);
        const double w = span > 0 ? (double)(g->t_us - t[k]) / span : 0.0;
        src[2 * m] = xy[k][0] + w * (xy[k + 1][0] - xy[k][0]);
        src[2 * m + 1] = xy[k][1] + w * (xy[k + 1][1] - xy[k][1]);
        dst[2 * m] = g->x;
        dst[2 * m + 1] = g->y;
        ft[m] = g->t_us;
        m++;
    }
    if (m < 3 || align_rigid_2d(src, dst, m, e->R, e->t) != 0) {
        free(src);
        free(dst);
        free(ft);
        return -1;
    }
    int64_t last_off = INT64_MIN; /* the last fix the raw error was EVAL_SETTLED_M or more at */
    double sr = 0, sa = 0;
    e->raw_max = e->aligned_max = 0;
    for (size_t i = 0; i < m; i++) {
        const double x = src[2 * i], y = src[2 * i + 1];
        const double dr = hypot(x - dst[2 * i], y - dst[2 * i + 1]);
        const double ax = e->R[0] * x + e->R[1] * y + e->t[0];
        const double ay = e->R[2] * x + e->R[3] * y + e->t[1];
        const double da = hypot(ax - dst[2 * i], ay - dst[2 * i + 1]);
        src[2 * i] = da; /* src[2 i] is read above and not needed again: the per-fix errors */
        sr += dr;
        sa += da;
        e->raw_max = dr > e->raw_max ? dr : e->raw_max;
        e->aligned_max = da > e->aligned_max ? da : e->aligned_max;
        e->raw_final = dr;
        e->aligned_final = da;
        if (!(dr < EVAL_SETTLED_M)) last_off = ft[i];
    }
    /* settled: below EVAL_SETTLED_M from some fix to the end (NaN: not at the end) */
    e->raw_settled_s = last_off == ft[m - 1] ? NAN : last_off == INT64_MIN ? 0.0 : (double)(last_off - t[0]) * 1e-6;
    free(ft);
    e->n = m;
    e->raw_mean = sr / (double)m;
    e->aligned_mean = sa / (double)m;
    for (size_t i = 0; i < m; i++) dst[i] = src[2 * i];
    e->aligned_std = stats_std(dst, m);
    e->aligned_median = stats_times(dst, m).median; /* sorts dst */
    e->aligned_p90 = stats_quantile_sorted(dst, m, 0.9);
    free(src);
    free(dst);
    return 0;
}

double eval_map(const log_landmark_t *lm, size_t n_lm, const double (*map)[2], size_t n_map, const double R[4],
                const double t[2], double gate_m, size_t *matched)
{
    double s = 0;
    size_t k = 0;
    for (size_t j = 0; j < n_lm; j++) {
        double best = INFINITY;
        for (size_t i = 0; i < n_map; i++) {
            const double x = R[0] * map[i][0] + R[1] * map[i][1] + t[0];
            const double y = R[2] * map[i][0] + R[3] * map[i][1] + t[1];
            const double d = hypot(x - lm[j].x, y - lm[j].y);
            best = d < best ? d : best;
        }
        if (best < gate_m) {
            s += best;
            k++;
        }
    }
    if (matched) *matched = k;
    return k ? s / (double)k : NAN;
}
