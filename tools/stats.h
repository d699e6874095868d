/* Small statistics for benchmarks: order statistics, mean/std, paired log-ratio intervals. */
#ifndef LSLAM_TOOLS_STATS_H
#define LSLAM_TOOLS_STATS_H

#include <stddef.h>

typedef struct {
    double median, p99, max;
} stats_times_t;

/* sorts v in place */
stats_times_t stats_times(double *v, size_t n);
/* the q-quantile of sorted v by the nearest-rank rule (as p99 above); NaN when n = 0 */
double stats_quantile_sorted(const double *v, size_t n, double q);
double stats_mean(const double *v, size_t n);
double stats_std(const double *v, size_t n); /* sample std (n - 1) */
/* two-sided 95 % Student t quantile for df degrees of freedom */
double stats_t95(size_t df);
/* paired ratios a[i] / b[i]: geometric mean and its 95 % interval, count of a < b */
typedef struct {
    double geo_mean, lo, hi;
    size_t a_better, n;
} stats_ratio_t;
stats_ratio_t stats_paired_ratio(const double *a, const double *b, size_t n);

#endif
