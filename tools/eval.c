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

static int cmp_u32(const void *x, const void *y)
{
    const uint32_t a = *(const uint32_t *)x, b = *(const uint32_t *)y;
    return (a > b) - (a < b);
}

static int by_fid_tid(const void *x, const void *y)
{
    const uint32_t *a = x, *b = y;
    if (a[0] != b[0]) return a[0] < b[0] ? -1 : 1;
    return (a[1] > b[1]) - (a[1] < b[1]);
}

/* what filter landmark fid stands for: its entry in the sorted table (fid, tid); -1: not there */
static long stands_for(const uint32_t (*ident)[2], size_t n, uint32_t fid)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        const size_t mid = lo + (hi - lo) / 2;
        if (ident[mid][0] < fid) lo = mid + 1;
        else hi = mid;
    }
    return lo < n && ident[lo][0] == fid ? (long)lo : -1;
}

int eval_association(const uint32_t (*pairs)[2], size_t n, const uint32_t (*every)[2], size_t n_every,
                     const uint32_t *map_ids, size_t n_map, eval_assoc_t *out)
{
    *out = (eval_assoc_t){NAN, NAN, 0, 0, 0};
    if (every == NULL) {
        every = pairs;
        n_every = n;
    }
    uint32_t(*s)[2] = malloc((n_every + 1) * sizeof(*s));
    uint32_t(*ident)[2] = malloc((n_every + 1) * sizeof(*ident)); /* (fid, the tid it stands for), by fid */
    uint32_t *t = malloc((n_map + 1) * sizeof(*t));
    if (s == NULL || ident == NULL || t == NULL) {
        free(s);
        free(ident);
        free(t);
        return -1;
    }
    memcpy(s, every, n_every * sizeof(*s));
    qsort(s, n_every, sizeof(*s), by_fid_tid);
    size_t ni = 0;
    for (size_t i = 0; i < n_every;) {
        size_t j = i, best = 0;
        uint32_t bt = LSLAM_ID_UNKNOWN;
        while (j < n_every && s[j][0] == s[i][0]) {
            size_t e = j;
            while (e < n_every && s[e][0] == s[j][0] && s[e][1] == s[j][1]) e++;
            if (e - j > best) { /* ascending tid: the first of the largest wins a tie */
                best = e - j;
                bt = s[j][1];
            }
            j = e;
        }
        if (s[i][0] != LSLAM_ID_UNKNOWN) {
            ident[ni][0] = s[i][0];
            ident[ni][1] = bt;
            ni++;
        }
        i = j;
    }
    size_t nt = 0, right = 0, nc = 0, used = 0;
    for (size_t i = 0; i < n; i++) {
        if (pairs[i][1] == LSLAM_ID_UNKNOWN) {
            nc++;
            used += pairs[i][0] != LSLAM_ID_UNKNOWN;
            continue;
        }
        nt++;
        const long q = pairs[i][0] != LSLAM_ID_UNKNOWN ? stands_for((const uint32_t(*)[2])ident, ni, pairs[i][0]) : -1;
        right += q >= 0 && ident[q][1] == pairs[i][1];
    }
    out->right = nt > 0 ? (double)right / (double)nt : NAN;
    out->clutter_used = nc > 0 ? (double)used / (double)nc : NAN;
    size_t nm = 0;
    for (size_t i = 0; i < n_map; i++) {
        const long q = map_ids[i] != LSLAM_ID_UNKNOWN ? stands_for((const uint32_t(*)[2])ident, ni, map_ids[i]) : -1;
        if (q < 0) {
            out->unjudged++;
        } else if (ident[q][1] == LSLAM_ID_UNKNOWN) {
            out->false_lm++;
        } else {
            t[nm++] = ident[q][1];
        }
    }
    qsort(t, nm, sizeof(*t), cmp_u32);
    for (size_t i = 1; i < nm; i++) out->copies += t[i] == t[i - 1];
    free(s);
    free(ident);
    free(t);
    return 0;
}
