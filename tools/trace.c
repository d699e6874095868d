/* The particle set's line of `--trace`: see trace.h. */
#include "trace.h"

#include "geom.h" /* M_PI */

#include <math.h>
#include <stdlib.h>
#include <string.h>

int trace_buf_alloc(trace_buf_t *b, uint16_t n)
{
    const size_t m = n > 0u ? n : 1u;
    *b = (trace_buf_t){malloc(m * sizeof(double)), malloc(m * sizeof(float)), malloc(m * sizeof(uint16_t)), malloc(m)};
    if (b->dev == NULL || b->lw == NULL || b->par == NULL || b->seen == NULL) {
        trace_buf_free(b);
        return -1;
    }
    return 0;
}

void trace_write(FILE *fp, const trace_buf_t *b, uint16_t np, int64_t t_us, const lslam_step_report_t *rep,
                 double nees)
{
    const eval_trace_t row = {(double)t_us * 1e-6, rep->n_obs, rep->matched, rep->new_landmarks, rep->ignored,
                              (double)rep->ess, rep->resampled, eval_survivors(b->par, np, b->seen),
                              eval_weighted_rms(b->dev, b->lw, np) * 180.0 / M_PI, nees};
    eval_trace_line(fp, &row);
}

void trace_buf_free(trace_buf_t *b)
{
    free(b->dev);
    free(b->lw);
    free(b->par);
    free(b->seen);
    *b = (trace_buf_t){NULL, NULL, NULL, NULL};
}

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
