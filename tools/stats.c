#include "stats.h"

#include <math.h>
#include <stdlib.h>

static int cmp_d(const void *a, const void *b)
{
    const double x = *(const double *)a;
    const double y = *(const double *)b;
    return (x > y) - (x < y);
}

double stats_quantile_sorted(const double *v, size_t n, double q)
{
    if (n == 0) return NAN;
    size_t i = (size_t)ceil(q * (double)n);
    if (i > 0) {
        i--;
    }
    return v[i < n ? i : n - 1];
}

stats_times_t stats_times(double *v, size_t n)
{
    stats_times_t t = {NAN, NAN, NAN};
    if (n == 0) {
        return t;
    }
    qsort(v, n, sizeof(double), cmp_d);
    t.median = (n % 2) ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
    t.p99 = stats_quantile_sorted(v, n, 0.99);
    t.max = v[n - 1];
    return t;
}

double stats_mean(const double *v, size_t n)
{
    double s = 0.0;
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        if (isfinite(v[i])) {
            s += v[i];
            k++;
        }
    }
    return k ? s / (double)k : NAN;
}

double stats_std(const double *v, size_t n)
{
    const double m = stats_mean(v, n);
    double s = 0.0;
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        if (isfinite(v[i])) {
            s += (v[i] - m) * (v[i] - m);
            k++;
        }
    }
    return k > 1 ? sqrt(s / (double)(k - 1)) : 0.0;
}

double stats_t95(size_t df)
{
    static const double t[] = {0,     12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                               2.201, 2.179,  2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080,
                               2.074, 2.069,  2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
    if (df == 0) {
        return INFINITY;
    }
    if (df <= 30) {
        return t[df];
    }
    return df <= 60 ? 2.000 : (df <= 120 ? 1.980 : 1.960);
}

stats_ratio_t stats_paired_ratio(const double *a, const double *b, size_t n)
{
    stats_ratio_t r = {NAN, NAN, NAN, 0, 0};
    double s = 0.0;
    double s2 = 0.0;
    for (size_t i = 0; i < n; i++) {
        if (!(a[i] > 0.0) || !(b[i] > 0.0) || !isfinite(a[i]) || !isfinite(b[i])) {
            continue;
        }
        const double l = log(a[i] / b[i]);
        s += l;
        s2 += l * l;
        r.n++;
        r.a_better += a[i] < b[i];
    }
    if (r.n == 0) {
        return r;
    }
    const double m = s / (double)r.n;
    const double var = r.n > 1 ? (s2 - (double)r.n * m * m) / (double)(r.n - 1) : 0.0;
    const double h = r.n > 1 ? stats_t95(r.n - 1) * sqrt(fmax(var, 0.0) / (double)r.n) : INFINITY;
    r.geo_mean = exp(m);
    r.lo = exp(m - h);
    r.hi = exp(m + h);
    return r;
}
