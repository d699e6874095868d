/* The 6-DoF drive and its run (drive3.h). */
#include "drive3.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "lslam/checkpoint.h"
#include "lslam/mapio.h"
#include "lslam/model3.h"
#include "conf.h"
#include "trace.h"
#include "ospa.h"
#include "stats.h"

int drive3_alloc(drive3_t *d, size_t n, size_t n_lm, size_t obs_cap, int points)
{
    memset(d, 0, sizeof(*d));
    d->loop_step = DRIVE3_NO_LOOP;
    d->has_truth = 1;
    d->start_R[0] = d->start_R[4] = d->start_R[8] = 1.0;
    d->n = n;
    d->n_lm = n_lm;
    d->obs_cap = obs_cap;
    d->t_us = calloc(n, sizeof(*d->t_us));
    d->u = calloc(n, sizeof(*d->u));
    d->p = calloc(n, sizeof(*d->p));
    d->R = calloc(n, sizeof(*d->R));
    d->first = calloc(n, sizeof(*d->first));
    d->count = calloc(n, sizeof(*d->count));
    d->lm = calloc(n_lm > 0 ? n_lm : 1, sizeof(*d->lm));
    if (points) {
        d->pts = calloc(obs_cap > 0 ? obs_cap : 1, sizeof(*d->pts));
    } else {
        d->sph = calloc(obs_cap > 0 ? obs_cap : 1, sizeof(*d->sph));
    }
    if (!d->t_us || !d->u || !d->p || !d->R || !d->first || !d->count || !d->lm || (!d->pts && !d->sph)) {
        drive3_free(d);
        return -1;
    }
    return 0;
}

void drive3_free(drive3_t *d)
{
    free(d->t_us);
    free(d->u);
    free(d->p);
    free(d->R);
    free(d->first);
    free(d->count);
    free(d->pts);
    free(d->sph);
    free(d->lm);
    memset(d, 0, sizeof(*d));
    d->loop_step = DRIVE3_NO_LOOP;
}

static int push_slot(drive3_t *d, size_t k)
{
    if (k >= d->n || d->n_obs >= d->obs_cap || d->count[k] >= LSLAM3_MAX_OBS) return -1;
    if (d->count[k] == 0) d->first[k] = (uint32_t)d->n_obs;
    d->count[k]++;
    return 0;
}

int drive3_push_point(drive3_t *d, size_t k, const lslam3_point_t *o)
{
    if (d->pts == NULL || push_slot(d, k) != 0) return -1;
    d->pts[d->n_obs++] = *o;
    return 0;
}

int drive3_push_sph(drive3_t *d, size_t k, const lslam3_obs_t *o)
{
    if (d->sph == NULL || push_slot(d, k) != 0) return -1;
    d->sph[d->n_obs++] = *o;
    return 0;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double drive3_rot_err_deg(const float R[9], const double Rt[9])
{
    double tr = 0.0;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) tr += (double)R[3 * k + i] * Rt[3 * k + i];
    double c = 0.5 * (tr - 1.0);
    if (c > 1.0) c = 1.0;
    if (c < -1.0) c = -1.0;
    return acos(c) * 180.0 / M_PI;
}

void drive3_tum(FILE *fp, int64_t t_us, const float p[3], const float R[9])
{
    double q[4]; /* w x y z */
    const double tr = (double)R[0] + R[4] + R[8];
    if (tr > 0) {
        const double s = 0.5 / sqrt(tr + 1.0);
        q[0] = 0.25 / s;
        q[1] = ((double)R[7] - R[5]) * s;
        q[2] = ((double)R[2] - R[6]) * s;
        q[3] = ((double)R[3] - R[1]) * s;
    } else if (R[0] > R[4] && R[0] > R[8]) {
        const double s = 2.0 * sqrt(1.0 + R[0] - R[4] - R[8]);
        q[0] = ((double)R[7] - R[5]) / s;
        q[1] = 0.25 * s;
        q[2] = ((double)R[1] + R[3]) / s;
        q[3] = ((double)R[2] + R[6]) / s;
    } else if (R[4] > R[8]) {
        const double s = 2.0 * sqrt(1.0 + R[4] - R[0] - R[8]);
        q[0] = ((double)R[2] - R[6]) / s;
        q[1] = ((double)R[1] + R[3]) / s;
        q[2] = 0.25 * s;
        q[3] = ((double)R[5] + R[7]) / s;
    } else {
        const double s = 2.0 * sqrt(1.0 + R[8] - R[0] - R[4]);
        q[0] = ((double)R[3] - R[1]) / s;
        q[1] = ((double)R[2] + R[6]) / s;
        q[2] = ((double)R[5] + R[7]) / s;
        q[3] = 0.25 * s;
    }
    fprintf(fp, "%.6f %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n", (double)t_us * 1e-6, (double)p[0], (double)p[1],
            (double)p[2], q[1], q[2], q[3], q[0]);
}

static double dist3(const float a[3], const double b[3])
{
    return sqrt(pow(a[0] - b[0], 2) + pow(a[1] - b[1], 2) + pow(a[2] - b[2], 2));
}

/* dead reckoning over (t_k - 1, t_k] with the core's model and u held from step k - 1 */
static void dr_step(const drive3_t *d, size_t k, float p[3], float R[9])
{
    const float *u = d->u[k - 1];
    const float dt = (float)((double)(d->t_us[k] - d->t_us[k - 1]) * 1e-6);
    if (d->motion == LSLAM3_MOTION_AIRPLANE) {
        (void)lslam_airplane_step(p, R, u[0], u[1], u[2], dt);
    } else {
        const float vb[3] = {u[0], u[1], u[2]};
        const float wb[3] = {u[3], u[4], u[5]};
        (void)lslam_rigid_step(p, R, vb, wb, dt);
    }
}

int drive3_run(const drive3_t *d, const lslam3_params_t *prm, uint64_t seed, FILE *trajectory, drive3_result_t *res,
               char *err, size_t errlen)
{
    return drive3_run_traced(d, prm, seed, NULL, 0, trajectory, res, NULL, err, errlen);
}

/* the filter initialised, then a map, a global start or a resume of keep (may be NULL) applied:
 * the drive's first step to run, or (size_t)-1 with err */
static size_t drive3_start(lslam3_filter_t *f, const drive3_t *d, const lslam3_params_t *prm, const keep_opts_t *keep,
                           const float p0[3], char *err, size_t errlen)
{
    lslam_status_t st = LSLAM_OK;
    if (keep != NULL && keep->map != NULL) {
        lslam_map_error_t why = LSLAM_MAP_OK;
        st = lslam3_map_load(f, keep->map, keep->map_len, &why);
        if (st != LSLAM_OK) {
            snprintf(err, errlen, "the filter cannot start on the map: %s",
                     st == LSLAM_ERR_NUMERIC ? lslam_map_error_str(why) : lslam_status_str(st));
            return (size_t)-1;
        }
    }
    if (keep != NULL && keep->spread_m > 0.0) {
        float lo[4], hi[4];
        for (int c = 0; c < 3; c++) {
            lo[c] = (float)(p0[c] + keep->spread_off[c] - keep->spread_m);
            hi[c] = (float)(p0[c] + keep->spread_off[c] + keep->spread_m);
        }
        lo[3] = (float)-keep->spread_turn_rad;
        hi[3] = (float)keep->spread_turn_rad;
        if (lslam3_spread(f, lo, hi) != LSLAM_OK) {
            snprintf(err, errlen, "the filter refused the spread start");
            return (size_t)-1;
        }
    }
    if (keep == NULL || keep->resume == NULL) return 0;
    lslam_ckpt_error_t why = LSLAM_CKPT_OK;
    st = lslam3_checkpoint_restore(f, keep->resume + RUN_CKPT_HEAD, keep->resume_len - RUN_CKPT_HEAD, &why);
    if (st != LSLAM_OK || keep->resume_next >= d->n) {
        snprintf(err, errlen, "the checkpoint cannot go on here: %s",
                 st != LSLAM_OK ? lslam_ckpt_error_str(why) : "it is at this drive's end or past it (nothing left)");
        return (size_t)-1;
    }
    if (prm->kind != f->prm.kind || prm->n_particles != f->prm.n_particles) {
        snprintf(err, errlen, "the checkpoint is of %s with %u particles, not the run asked for",
                 lslam_filter_name(f->prm.kind), (unsigned)f->prm.n_particles);
        return (size_t)-1;
    }
    f->prm.localise = prm->localise; /* --localise: on from here without new landmarks */
    return (size_t)keep->resume_next;
}

/* the map against the truth: the true landmarks observed at least once (an observation's id is its
 * landmark's index + 1) against particle best's map, OSPA with c 1 m, p 2 */
static void drive3_map_score(const drive3_t *d, const lslam3_filter_t *f, uint16_t best, drive3_result_t *res)
{
    res->true_landmarks = 0;
    res->map_ospa_m = NAN;
    if (!d->has_truth || d->lm == NULL || d->n_lm == 0) return;
    unsigned char *seen = calloc(d->n_lm, 1);
    const uint16_t nm = lslam3_landmark_count(f, best);
    double *t = calloc(d->n_lm * 3, sizeof(double));
    double *m = calloc((size_t)nm * 3 + 3, sizeof(double));
    if (seen == NULL || t == NULL || m == NULL) {
        free(seen);
        free(t);
        free(m);
        return;
    }
    for (size_t i = 0; i < d->n_obs; i++) {
        const uint32_t id = d->pts != NULL ? d->pts[i].id : d->sph[i].id;
        if (id >= 1u && id <= d->n_lm) seen[id - 1u] = 1;
    }
    size_t nt = 0;
    for (size_t j = 0; j < d->n_lm; j++) {
        if (!seen[j]) continue;
        for (int q = 0; q < 3; q++) t[3 * nt + (size_t)q] = d->lm[j][q];
        nt++;
    }
    size_t k = 0;
    for (uint16_t l = 0; l < nm; l++) {
        float x[3];
        if (lslam3_landmark_get(f, best, l, x, NULL, NULL) != LSLAM_OK) continue;
        for (int q = 0; q < 3; q++) m[3 * k + (size_t)q] = x[q];
        k++;
    }
    res->true_landmarks = (uint32_t)nt;
    res->map_ospa_m = eval_ospa_d(t, nt, m, k, 3, 1.0, 2.0);
    free(seen);
    free(t);
    free(m);
}

/* the position NEES e^T P^-1 e (3 degrees of freedom) of error e under covariance P {xx, xy, xz,
 * yy, yz, zz}; NaN when P is not positive definite */
static double nees3(const float P[6], const double e[3])
{
    /* Cholesky of the 3 x 3 */
    const double a = P[0], b = P[1], c = P[2], d = P[3], f = P[4], g = P[5];
    if (!(a > 0.0)) return NAN;
    const double l11 = sqrt(a), l21 = b / l11, l31 = c / l11;
    const double t22 = d - l21 * l21;
    if (!(t22 > 0.0)) return NAN;
    const double l22 = sqrt(t22), l32 = (f - l31 * l21) / l22;
    const double t33 = g - l31 * l31 - l32 * l32;
    if (!(t33 > 0.0)) return NAN;
    const double l33 = sqrt(t33);
    const double y1 = e[0] / l11, y2 = (e[1] - l21 * y1) / l22, y3 = (e[2] - l31 * y1 - l32 * y2) / l33;
    return y1 * y1 + y2 * y2 + y3 * y3;
}

void drive3_trace_step(FILE *fp, const lslam3_filter_t *f, uint16_t np, int64_t t_us, const lslam_step_report_t *rep,
                       const float R[9], double nees, const trace_buf_t *b)
{
    for (uint16_t i = 0; i < np; i++) {
        float pi[3], Ri[9];
        double Rt[9];
        b->dev[i] = 0.0;
        if (lslam3_particle_pose(f, i, pi, NULL, Ri) == LSLAM_OK) {
            for (int j = 0; j < 9; j++) Rt[j] = (double)Ri[j];
            b->dev[i] = drive3_rot_err_deg(R, Rt) * M_PI / 180.0;
        }
        b->lw[i] = lslam3_log_weight(f, i);
        b->par[i] = lslam3_particle_parent(f, i);
    }
    trace_write(fp, b, np, t_us, rep, nees);
}

int drive3_run_traced(const drive3_t *d, const lslam3_params_t *prm, uint64_t seed, const keep_opts_t *keep,
                      int rotation_oracle, FILE *trajectory, drive3_result_t *res, drive3_trace_t *trace, char *err,
                      size_t errlen)
{
    memset(res, 0, sizeof(*res));
    res->loop_closure_error_m = NAN;
    err[0] = '\0';
    if (d->n == 0 || prm->motion != d->motion) {
        snprintf(err, errlen, d->n == 0 ? "an empty drive" : "the filter's motion model is not the drive's");
        return -1;
    }
    if (rotation_oracle && !d->has_truth) {
        snprintf(err, errlen, "--heading-oracle needs a drive with its truth");
        return -1;
    }
    lslam3_filter_t *f = calloc(1, sizeof(*f));
    double *ms = calloc(2 * d->n, sizeof(double));
    if (f == NULL || ms == NULL) {
        free(f);
        free(ms);
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    /* touch every page of the filter now: its first use inside the timed steps would otherwise
     * count the kernel's page faults as filter time */
    for (size_t i = 0; i < sizeof(*f); i += 4096) ((volatile unsigned char *)f)[i] = 0;
    float p0[3], R0[9];
    for (int i = 0; i < 3; i++) p0[i] = (float)(d->has_truth ? d->p[0][i] : d->start_p[i]);
    for (int i = 0; i < 9; i++) R0[i] = (float)(d->has_truth ? d->R[0][i] : d->start_R[i]);
    lslam_status_t st = lslam3_init(f, prm, p0, R0, seed);
    size_t k0 = 0;
    if (st == LSLAM_OK && (k0 = drive3_start(f, d, prm, keep, p0, err, errlen)) == (size_t)-1) {
        free(f);
        free(ms);
        return -1;
    }
    float dp[3], dR[9];
    memcpy(dp, p0, sizeof(dp));
    memcpy(dR, R0, sizeof(dR));
    lslam_r3_orthonormalise(dR);
    for (size_t k = 1; k < k0; k++) dr_step(d, k, dp, dR); /* dead reckoning up to a resume's step */
    const uint32_t resamples0 = lslam3_counters(f)->resamples; /* a resume's: the share is of the steps run */
    double e_sum = 0, r_sum = 0, de_sum = 0, dr_sum = 0;
    size_t ne = 0;
    double *nees = ms + d->n; /* the position NEES at the steps with truth */
    /* the heaviest particle's association against the truth's ids, where the drive has them */
    const int ids = d->has_truth && d->lm != NULL && d->n_lm > 0;
    uint32_t(*pairs)[2] = ids ? malloc((d->n_obs + 1) * sizeof(*pairs)) : NULL;
    /* every particle's record too, for what each landmark stands for */
    uint32_t(*every)[2] = ids ? malloc((d->n_obs * prm->n_particles + 1) * sizeof(*every)) : NULL;
    size_t n_pairs = 0, n_every = 0;
    if (ids && (pairs == NULL || every == NULL)) {
        snprintf(err, errlen, "out of memory (the association's truth)");
        st = LSLAM_ERR_STATE;
    }
    size_t nn = 0;
    double nees_sum = 0.0;
    trace_buf_t tb = {NULL, NULL, NULL, NULL}; /* --trace's scratch, once for the run */
    if (st == LSLAM_OK && trace != NULL && trace->steps != NULL && trace_buf_alloc(&tb, prm->n_particles) != 0) {
        snprintf(err, errlen, "out of memory (the trace)");
        st = LSLAM_ERR_STATE;
    }
    for (size_t k = k0; k < d->n && st == LSLAM_OK; k++) {
        if (k > 0) dr_step(d, k, dp, dR);
        const double t0 = now_s();
        if (rotation_oracle) {
            float Rt[9];
            for (int i = 0; i < 9; i++) Rt[i] = (float)d->R[k][i];
            st = lslam3_control_aided(f, d->t_us[k], d->u[k], Rt);
        } else {
            st = lslam3_control(f, d->t_us[k], d->u[k]);
        }
        lslam_step_report_t rep;
        const int scanned = st == LSLAM_OK && d->count[k] > 0;
        if (scanned) {
            st = d->pts != NULL ? lslam3_observe_points(f, d->t_us[k], &d->pts[d->first[k]], d->count[k], &rep)
                                : lslam3_observe(f, d->t_us[k], &d->sph[d->first[k]], d->count[k], &rep);
            res->scans++;
        }
        ms[ne] = (now_s() - t0) * 1e3;
        if (st != LSLAM_OK) {
            snprintf(err, errlen, "step %zu (t = %.6f s): %s", k + 1, (double)d->t_us[k] * 1e-6, lslam_status_str(st));
            break;
        }
        if (pairs != NULL && d->count[k] > 0) {
            /* the heaviest particle's association of this scan against the truth's ids */
            const uint16_t bp = lslam3_best_particle(f);
            for (uint16_t j = 0; j < d->count[k]; j++) {
                const size_t o = (size_t)d->first[k] + j;
                const uint32_t tid = d->pts != NULL ? d->pts[o].id : d->sph[o].id;
                pairs[n_pairs][0] = lslam3_obs_landmark(f, bp, j);
                pairs[n_pairs][1] = tid;
                n_pairs++;
                for (uint16_t q = 0; q < prm->n_particles; q++) {
                    every[n_every][0] = lslam3_obs_landmark(f, q, j);
                    every[n_every][1] = tid;
                    n_every++;
                }
            }
        }
        if (keep != NULL && keep->checkpoint_every != 0u && d->count[k] > 0 &&
            res->scans % keep->checkpoint_every == 0u &&
            run_checkpoint_write(keep->checkpoint, NULL, f, (uint64_t)k + 1u, err, errlen) != 0) {
            st = LSLAM_ERR_STATE;
            break;
        }
        float p[3], R[9];
        lslam3_estimate(f, p, R);
        if (trajectory != NULL) drive3_tum(trajectory, d->t_us[k], p, R);
        if (trace != NULL && trace->est != NULL) {
            for (int i = 0; i < 3; i++) trace->est[k][i] = p[i];
        }
        ne++;
        double q = NAN;
        float Pc[6];
        if (d->has_truth && lslam3_position_cov(f, Pc) == LSLAM_OK) {
            const double ev[3] = {(double)p[0] - d->p[k][0], (double)p[1] - d->p[k][1], (double)p[2] - d->p[k][2]};
            q = nees3(Pc, ev);
            if (isfinite(q)) {
                nees[nn++] = q;
                nees_sum += q;
            }
        }
        if (scanned && tb.dev != NULL) drive3_trace_step(trace->steps, f, prm->n_particles, d->t_us[k], &rep, R, q, &tb);
        if (!d->has_truth) continue;
        const double e = dist3(p, d->p[k]);
        const double de = dist3(dp, d->p[k]);
        res->rot_err_final_deg = drive3_rot_err_deg(R, d->R[k]);
        e_sum += e;
        r_sum += res->rot_err_final_deg;
        de_sum += de;
        dr_sum += drive3_rot_err_deg(dR, d->R[k]);
        res->pos_err_final = e;
        res->dr_pos_err_final = de;
        if (k == d->loop_step) res->loop_closure_error_m = e;
    }
    const int ok = st == LSLAM_OK;
    if (ok) {
        const lslam3_counters_t *c = lslam3_counters(f);
        res->steps = ne;
        const double nt = d->has_truth ? (double)ne : NAN;
        res->pos_err_mean = e_sum / nt;
        res->rot_err_mean_deg = r_sum / nt;
        res->dr_pos_err_mean = de_sum / nt;
        res->dr_rot_err_mean_deg = dr_sum / nt;
        if (!d->has_truth) {
            res->pos_err_final = res->rot_err_final_deg = res->dr_pos_err_final = NAN;
        }
        res->nees_mean = nn > 0 ? nees_sum / (double)nn : NAN;
        res->nees_median = nn > 0 ? stats_times(nees, nn).median : NAN;
        const stats_times_t tt = stats_times(ms, ne);
        res->ms_median = tt.median;
        res->ms_p99 = tt.p99;
        res->ms_max = tt.max;
        uint16_t best = 0;
        for (uint16_t i = 1; i < prm->n_particles; i++)
            if (lslam3_log_weight(f, i) > lslam3_log_weight(f, best)) best = i;
        res->landmarks = lslam3_landmark_count(f, best);
        drive3_map_score(d, f, best, res);
        res->assoc = (eval_assoc_t){NAN, NAN, 0, 0, 0};
        if (pairs != NULL) {
            const uint16_t nl = lslam3_landmark_count(f, best);
            uint32_t *lid = malloc(((size_t)nl + 1u) * sizeof(*lid));
            size_t ni = 0;
            for (uint16_t l = 0; lid != NULL && l < nl; l++) {
                if (lslam3_landmark_get(f, best, l, NULL, NULL, &lid[ni]) == LSLAM_OK) ni++;
            }
            if (lid == NULL || eval_association((const uint32_t(*)[2])pairs, n_pairs, (const uint32_t(*)[2])every,
                                                n_every, lid, ni, &res->assoc) != 0) {
                free(lid);
                snprintf(err, errlen, "out of memory (the association's truth)");
                trace_buf_free(&tb);
    free(pairs);
                free(every);
                free(f);
                free(ms);
                return -1;
            }
            free(lid);
        }
        if (trace != NULL && trace->map != NULL) {
            trace->n_map = 0;
            for (uint16_t l = 0; l < lslam3_landmark_count(f, best) && trace->n_map < trace->map_cap; l++) {
                float m[3];
                if (lslam3_landmark_get(f, best, l, m, NULL, NULL) == LSLAM_OK) {
                    for (int i = 0; i < 3; i++) trace->map[trace->n_map][i] = m[i];
                    trace->n_map++;
                }
            }
        }
        res->resamples = c->resamples;
        res->pool_full = c->pool_full;
        res->numeric_faults = c->numeric_faults;
        res->psd_repairs = c->psd_repairs;
        res->capped = c->capped;
        res->unmapped = c->unmapped;
        res->joint_runs = c->joint_runs;
        res->joint_unpaired = c->joint_unpaired;
        res->joint_cut = c->joint_cut;
        res->retired = c->retired;
        res->band_started = c->band_started;
        res->revisits = c->revisits;
        res->revisit_refused = c->revisit_refused;
        res->promoted = c->promoted;
        res->deleted = c->deleted;
        res->resample_share = res->scans > 0 ? (double)(c->resamples - resamples0) / (double)res->scans : 0.0;
    } else if (err[0] == '\0') {
        lslam_param_error_t why;
        const int named = st == LSLAM_ERR_CONFIG && lslam3_params_check(prm, &why) == LSLAM_ERR_CONFIG;
        describe_param_error(err, errlen, named ? &why : NULL, st);
    }
    const int saved = !ok || keep == NULL || keep->save_map == NULL ||
                      map_file_write3(f, lslam3_best_particle(f), keep->save_map, err, errlen) == 0;
    free(f);
    free(ms);
    free(pairs);
    free(every);
    return ok && saved ? 0 : -1;
}

int drive3_write_events(const drive3_t *d, const lslam3_params_t *prm, const char *path, char *err, size_t errlen)
{
    FILE *fp = fopen(path, "wb");
    if (fp == NULL) {
        snprintf(err, errlen, "cannot write %s: %s", path, strerror(errno));
        return -1;
    }
    const uint32_t head[2] = {d->motion, d->pts != NULL ? 1u : 0u};
    float h[24];
    for (int i = 0; i < 3; i++) h[i] = (float)(d->has_truth ? d->p[0][i] : d->start_p[i]);
    for (int i = 0; i < 9; i++) h[3 + i] = (float)(d->has_truth ? d->R[0][i] : d->start_R[i]);
    for (int i = 0; i < 3; i++) {
        h[12 + i] = prm->sigma_v_mps[i];
        h[15 + i] = prm->sigma_w_rps[i];
    }
    const float rest[6] = {prm->sigma_range_m, prm->sigma_az_rad, prm->sigma_el_rad, prm->max_obs_range_m,
                           prm->gate_chi2, prm->new_chi2};
    memcpy(&h[18], rest, sizeof(rest));
    fwrite("LSEV3", 1, 5, fp);
    fwrite(head, sizeof(uint32_t), 2, fp);
    fwrite(h, sizeof(float), 24, fp);
    for (size_t k = 0; k < d->n; k++) {
        fwrite(&d->t_us[k], sizeof(int64_t), 1, fp);
        fwrite(d->u[k], sizeof(float), 6, fp);
        fwrite(&d->count[k], sizeof(uint16_t), 1, fp);
        for (uint16_t j = 0; j < d->count[k]; j++) {
            const size_t o = d->first[k] + j;
            if (d->pts != NULL) {
                fwrite(d->pts[o].z, sizeof(float), 3, fp);
                fwrite(d->pts[o].Q, sizeof(float), 6, fp);
            } else {
                const float s[3] = {d->sph[o].range_m, d->sph[o].az_rad, d->sph[o].el_rad};
                fwrite(s, sizeof(float), 3, fp);
            }
        }
    }
    if (ferror(fp) || fclose(fp) != 0) {
        snprintf(err, errlen, "cannot write %s", path);
        return -1;
    }
    return 0;
}
