/* The particle set's line of `--trace`: see trace.h. */
#include "trace.h"

#include <math.h>
#include <string.h>

void eval_trace_header(FILE *fp)
{
    fprintf(fp, "# t_s n_obs matched new ignored ess resampled survivors spread_deg nees\n");
}

void eval_trace_line(FILE *fp, const eval_trace_t *r)
{
    fprintf(fp, "%.6f %u %u %u %u %.3f %u %u %.4f %.6g\n", r->t_s, r->n_obs, r->matched, r->new_lm, r->ignored,
            r->ess, r->resampled, r->survivors, r->spread_deg, r->nees);
}

unsigned eval_survivors(const uint16_t *parent, uint16_t n, uint8_t *seen)
{
    memset(seen, 0, n);
    unsigned c = 0;
    for (uint16_t i = 0; i < n; i++) {
        if (parent[i] < n && seen[parent[i]] == 0u) {
            seen[parent[i]] = 1u;
            c++;
        }
    }
    return c;
}

double eval_weighted_rms(const double *dev, const float *logw, uint16_t n)
{
    float mx = -INFINITY;
    for (uint16_t i = 0; i < n; i++) mx = fmaxf(mx, logw[i]);
    if (!(mx > -INFINITY)) return NAN;
    double sw = 0.0, s = 0.0;
    for (uint16_t i = 0; i < n; i++) {
        const double w = exp((double)logw[i] - (double)mx);
        sw += w;
        s += w * dev[i] * dev[i];
    }
    return sqrt(s / sw);
}
