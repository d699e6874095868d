/* Kalman smoothing of one particle's lineage (host side; paper section 3.3, docs/algorithm.md
 * section 8): given the headings and the data association of the lineage, the robot translation
 * and the landmarks are linear-Gaussian, so their smoothed (all-data) estimate is one sparse
 * linear least-squares problem. A replay records what it needs with trace_event() after every
 * event; smooth_lineage() rebuilds the lineage of the final best particle and solves it. */
#ifndef LSLAM_TOOLS_SMOOTH_H
#define LSLAM_TOOLS_SMOOTH_H

#include <stddef.h>
#include <stdint.h>

#include "lslam/filter.h"
#include "log.h"

#ifdef __cplusplus
extern "C" {
#endif

/* every particle's heading, position, parent and association after every event of a log */
typedef struct {
    uint16_t np;
    size_t n_ev, n_obs;
    float *phi;       /* [n_ev][np] heading after event e */
    float *xy;        /* [n_ev][np][2] position after event e */
    uint16_t *parent; /* [n_ev][np] lslam_particle_parent() after event e */
    uint32_t *lm;     /* [n_obs][np] lslam_obs_landmark() of every observation of the log */
} trace_t;

int trace_init(trace_t *t, const drive_log_t *g, uint16_t np); /* 0, or -1: out of memory */
void trace_event(trace_t *t, const drive_log_t *g, size_t e, const lslam_filter_t *f);
void trace_free(trace_t *t);

/* one relative-position observation of a landmark from a node: m_lm - p_node ~ N(z, R) */
typedef struct {
    uint32_t node, lm;
    double z[2], R[3];
} smooth_obs_t;

/* the sparse problem: p_0 ~ N(prior, prior_var I); p_{j+1} - p_j ~ N(U_j, Q_j); observations.
 * Solves the normal equations (Eigen SimplicialLDLT, tools/smooth_solve.cpp) and writes the
 * smoothed p_0 .. p_{n_nodes-1}; *n_lm the landmarks it estimated. 0, or -1 (singular/memory). */
int smooth_solve(size_t n_nodes, const double prior[2], double prior_var, const double (*U)[2],
                 const double (*Q)[3], const smooth_obs_t *obs, size_t n_obs, double (*p)[2], size_t *n_lm);

/* nonlinear batch smoothing over every node pose (x, y, phi) and landmark: odometry factors
 * odo[j] (node j+1 in node j's frame, covariance odo_cov[j] row-major 3x3), range-bearing
 * factors, Huber weights beyond `huber` standard deviations (0: none), Gauss-Newton from the
 * poses given in `pose` (overwritten with the result). 0, or -1 (singular / bad input). */
typedef struct {
    uint32_t node, lm;
    double range, bearing;
} batch_obs_t;
typedef struct {
    int iterations;
    size_t landmarks, downweighted;
    double cost;
} batch_info_t;
int batch_solve(size_t n_nodes, const double prior[3], const double (*odo)[3], const double (*odo_cov)[9],
                const batch_obs_t *obs, size_t n_obs, double sr, double sb, double huber, int max_iter,
                double (*pose)[3], batch_info_t *info);

typedef struct {
    size_t nodes, observations, landmarks;
    double solve_s; /* wall time of building and solving */
    int batch;      /* the batch refinement ran */
    batch_info_t bi;
    double batch_s;
} smooth_info_t;

/* batch settings: observation noise (0: the filter's), fixed Huber threshold and iterations */
typedef struct {
    double sigma_range_m, sigma_bearing_rad;
} smooth_opts_t;
#define SMOOTH_BATCH_HUBER 3.0
#define SMOOTH_BATCH_ITER 50

/* the lineage of particle `last` (an index after the final event) through the recorded run;
 * out: the smoothed position at the start and at every scan with observations (t, x, y, phi with
 * the lineage's heading), the lineage's own filtered positions at the same times (may be NULL)
 * and, when batch is not NULL, the nonlinear batch solution of the same association from there.
 * heading_oracle: the run gave the filter the true heading (lslam_control_aided).
 * 0, or -1 with a message in err. */
int smooth_lineage(const trace_t *t, const drive_log_t *g, const lslam_params_t *prm, int heading_oracle,
                   uint16_t last, const smooth_opts_t *so, int64_t **t_out, double (**smoothed)[3],
                   double (**filtered)[3], double (**batch)[3], size_t *n_out, smooth_info_t *info, char *err,
                   size_t err_len);

#ifdef __cplusplus
}
#endif

#endif
