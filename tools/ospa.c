/* The maps' metrics (ospa.h): the OSPA distance between two point sets by the Hungarian method,
 * and the association against the truth. Plain C without the tools' other modules, so the
 * fuzzed 6-DoF drive runner links it. */
#include "ospa.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lslam/types.h"

/* the assignment of the rows of an n x n cost matrix (row-major) to its columns of least total
 * cost: the Hungarian method with potentials (Kuhn, Munkres; the O(n^3) form). Returns the cost. */
static double hungarian(const double *cost, size_t n, size_t *row_of_col)
{
    double *u = calloc(n + 1, sizeof(double)), *v = calloc(n + 1, sizeof(double));
    double *minv = malloc((n + 1) * sizeof(double));
    size_t *p = calloc(n + 1, sizeof(size_t)), *way = calloc(n + 1, sizeof(size_t));
    unsigned char *used = malloc(n + 1);
    double total = NAN;
    if (u == NULL || v == NULL || minv == NULL || p == NULL || way == NULL || used == NULL) goto out;
    /* 1-based: p[j] is the row assigned to column j, 0 none */
    for (size_t i = 1; i <= n; i++) {
        p[0] = i;
        size_t j0 = 0;
        for (size_t j = 0; j <= n; j++) {
            minv[j] = INFINITY;
            used[j] = 0;
        }
        do {
            used[j0] = 1;
            const size_t i0 = p[j0];
            double delta = INFINITY;
            size_t j1 = 0;
            for (size_t j = 1; j <= n; j++) {
                if (used[j]) continue;
                const double cur = cost[(i0 - 1) * n + (j - 1)] - u[i0] - v[j];
                if (cur < minv[j]) {
                    minv[j] = cur;
                    way[j] = j0;
                }
                if (minv[j] < delta) {
                    delta = minv[j];
                    j1 = j;
                }
            }
            for (size_t j = 0; j <= n; j++) {
                if (used[j]) {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
        } while (p[j0] != 0);
        do {
            const size_t j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
        } while (j0 != 0);
    }
    total = 0.0;
    for (size_t j = 1; j <= n; j++) {
        if (row_of_col != NULL) row_of_col[j - 1] = p[j] - 1;
        total += cost[(p[j] - 1) * n + (j - 1)];
    }
out:
    free(u);
    free(v);
    free(minv);
    free(p);
    free(way);
    free(used);
    return total;
}

double eval_ospa(const double (*a)[2], size_t m, const double (*b)[2], size_t n, double c, double p)
{
    return eval_ospa_d(&a[0][0], m, &b[0][0], n, 2, c, p);
}

double eval_ospa_d(const double *a, size_t m, const double *b, size_t n, int dim, double c, double p)
{
    const size_t k = m > n ? m : n;
    if (k == 0) return NAN;
    /* a square matrix: the missing entries of the smaller set cost c^p (a landmark unmatched) */
    double *cost = malloc(k * k * sizeof(double));
    if (cost == NULL) return NAN;
    const double cp = pow(c, p);
    for (size_t i = 0; i < k; i++) {
        for (size_t j = 0; j < k; j++) {
            if (i < m && j < n) {
                double d2 = 0.0;
                for (int q = 0; q < dim; q++) d2 += (a[(size_t)dim * i + q] - b[(size_t)dim * j + q]) *
                                                    (a[(size_t)dim * i + q] - b[(size_t)dim * j + q]);
                const double d = sqrt(d2);
                cost[i * k + j] = d < c ? pow(d, p) : cp;
            } else {
                cost[i * k + j] = cp;
            }
        }
    }
    const double total = hungarian(cost, k, NULL);
    free(cost);
    return pow(total / (double)k, 1.0 / p);
}

/* ---- the association against the truth (eval_association) ---------------------------------- */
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
