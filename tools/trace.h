/* `run --trace F` and `replay --trace F`: the particle set after each scan, one line a scan,
 * both dimensions (docs/datasets.md, "Following the particle set"). Plain C, no dependency: the
 * 6-DoF drive code the text fuzzer links uses it. */
#ifndef LSLAM_TOOLS_TRACE_H
#define LSLAM_TOOLS_TRACE_H

#include <stdint.h>
#include <stdio.h>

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
