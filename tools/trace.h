/* `run --trace F` and `replay --trace F`: the particle set after each scan, one line a scan,
 * both dimensions (docs/datasets.md, "Following the particle set"). Plain C, no dependency: the
 * 6-DoF drive code the text fuzzer links uses it. */
#ifndef LSLAM_TOOLS_TRACE_H
#define LSLAM_TOOLS_TRACE_H

#include <stdint.h>
#include <stdio.h>

#include "lslam/types.h"

typedef struct {
    double t_s;          /* the scan's time */
    unsigned n_obs;      /* observations fed */
    unsigned matched;    /* matched, new and ignored observations (summed over the particles) */
    unsigned new_lm;
    unsigned ignored;
    double ess;          /* the effective sample size before resampling */
    unsigned resampled;  /* 1: the set was resampled at this scan */
    unsigned survivors;  /* distinct particles of before the scan that the set now descends from */
    double spread_deg;   /* the weighted RMS of the particles' heading (6-DoF: rotation) about the estimate's */
    double nees;         /* the position NEES against the truth (NaN: no truth at this scan) */
} eval_trace_t;

/* a trace line's scratch, n particles of each: every particle's deviation [rad], log weight and
 * parent, and the survivors' marks. Allocated once per run (trace_buf_alloc: 0, or -1 out of
 * memory with nothing held); trace_buf_free frees what is held (all NULL: nothing) */
typedef struct {
    double *dev;
    float *lw;
    uint16_t *par;
    uint8_t *seen;
} trace_buf_t;
int trace_buf_alloc(trace_buf_t *b, uint16_t n);
void trace_buf_free(trace_buf_t *b);

/* one line from the scan's report and the set in b (its np particles' dev, lw and par filled by
 * the dimension's caller): the survivors, the weighted RMS of dev in degrees, nees. O(np) */
void trace_write(FILE *fp, const trace_buf_t *b, uint16_t np, int64_t t_us, const lslam_step_report_t *rep,
                 double nees);

/* the column names, one comment line */
void eval_trace_header(FILE *fp);
void eval_trace_line(FILE *fp, const eval_trace_t *r);

/* the distinct values among parent[0 .. n - 1], each below n (a resampling's parents); seen is n
 * bytes of scratch. O(n) */
unsigned eval_survivors(const uint16_t *parent, uint16_t n, uint8_t *seen);

/* sqrt(sum w_i dev_i^2 / sum w_i) with w_i = exp(logw_i - max logw); NaN when no weight is
 * positive. O(n) */
double eval_weighted_rms(const double *dev, const float *logw, uint16_t n);

#endif
