/* The OSPA distance between two point sets (ospa.h): the optimal assignment by the Hungarian
 * method. Plain C without the tools' other modules, so the fuzzed 6-DoF drive runner links it. */
#include "ospa.h"

#include <math.h>
#include <stdlib.h>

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
