#include "run.h"

#include <errno.h>

#include "lslam/checkpoint.h"
#include "lslam/mapio.h"

#include "lslam/runner.h"

#include "align.h"
#include "eval.h"
#include "geom.h"
#include "smooth.h"
#include "conf.h"
#include "stats.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <valgrind/callgrind.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void run_params_for_log(const drive_log_t *g, lslam_filter_kind_t kind, uint16_t particles, lslam_params_t *p)
{
    const log_meta_t *m = &g->meta;
    lslam_params_default(p, kind);
    p->n_particles = particles;
    p->vehicle = m->vehicle;
    p->sigma_v_mps = (float)m->sigma_v;
    if (m->vehicle.motion == LSLAM_MOTION_RATE) {
        p->sigma_omega_rps = (float)m->sigma_steer;
    } else {
        p->sigma_steer_rad = (float)m->sigma_steer;
    }
    p->sigma_range_m = (float)m->sigma_range;
    p->sigma_bearing_rad = (float)m->sigma_bearing;
    p->max_range_m = (float)m->max_range;
    p->fov_rad = (float)m->fov;
    if (m->promote_hits > 0) {
        p->promote_hits = (uint8_t)m->promote_hits;
        p->delete_misses = (uint8_t)m->delete_misses;
    }
    if (m->has_promote_scans) {
        p->promote_scans = (uint8_t)m->promote_scans;
    }
    if (m->retire_misses > 0) {
        p->retire_misses = (uint8_t)m->retire_misses;
    }
    if (m->band_new_scans > 0) {
        p->band_new_scans = (uint8_t)m->band_new_scans;
        p->band_new_sep_m = (float)m->band_new_sep_m;
    }
    if (m->gate_chi2 > 0.0) {
        p->gate_chi2 = (float)m->gate_chi2;
        p->new_chi2 = (float)(m->new_chi2 >= m->gate_chi2 ? m->new_chi2 : m->gate_chi2);
    }
}

void describe_params_error(char *buf, size_t n, const lslam_params_t *prm, lslam_status_t st)
{
    lslam_param_error_t why;
    const int named = st == LSLAM_ERR_CONFIG && lslam_params_check(prm, &why) == LSLAM_ERR_CONFIG;
    describe_param_error(buf, n, named ? &why : NULL, st);
}

uint16_t run_map_count(const lslam_filter_t *f, uint16_t particle)
{
    uint16_t n = 0;
    for (uint16_t i = 0; i < lslam_landmark_count(f, particle); i++) {
        lslam_landmark_est_t le;
        n = (uint16_t)(n + (lslam_landmark_get(f, particle, i, &le) == LSLAM_OK && le.confirmed != 0u));
    }
    return n;
}

void run_result_free(run_result_t *r)
{
    free(r->step_ms);
    free(r->t_us);
    free(r->est);
    free(r->tru);
    free(r->map);
    free(r->bt_path);
    memset(r, 0, sizeof(*r));
}

static void write_tum(FILE *fp, int64_t t_us, const lslam_pose_t *p)
{
    const double h = 0.5 * (double)p->phi_rad;
    fprintf(fp, "%.6f %.6f %.6f 0 0 0 %.9f %.9f\n", (double)t_us * 1e-6, (double)p->x_m, (double)p->y_m, sin(h),
            cos(h));
}

/* smooth the final best particle's lineage and evaluate it like the online estimate */
static int run_smooth(const drive_log_t *g, const run_opts_t *o, const lslam_filter_t *f, const trace_t *tr,
                      run_result_t *r)
{
    int64_t *ts = NULL;
    double (*sm)[3] = NULL;
    double (*fl)[3] = NULL;
    double (*bt)[3] = NULL;
    size_t n = 0;
    smooth_info_t info;
    const smooth_opts_t so = {o->batch_sigma_range_m, o->batch_sigma_bearing_rad};
    if (smooth_lineage(tr, g, &o->prm, o->heading_oracle, lslam_best_particle(f), &so, &ts, &sm, &fl, &bt, &n,
                       &info, r->smooth_err, sizeof(r->smooth_err)) != 0) {
        return -1;
    }
    r->bt_err_mean = r->bt_err_raw_mean = r->bt_err_median = r->bt_err_p90 = NAN;
    r->bt_iterations = info.bi.iterations;
    r->bt_downweighted = info.bi.downweighted;
    r->bt_s = info.batch_s;
    r->smoothed = 1;
    r->sm_end_gap = hypot(sm[n - 1][0] - fl[n - 1][0], sm[n - 1][1] - fl[n - 1][1]);
    r->sm_nodes = info.nodes;
    r->sm_obs = info.observations;
    r->sm_landmarks = info.landmarks;
    r->sm_solve_s = info.solve_s;
    r->sm_err_mean = r->sm_err_raw_mean = r->sm_err_max = NAN;
    r->lin_err_mean = r->lin_err_raw_mean = NAN;
    r->sm_map_err_mean = NAN;
    if (o->smoothed_trajectory != NULL) {
        for (size_t k = 0; k < n; k++) {
            const lslam_pose_t p = {(float)sm[k][0], (float)sm[k][1], (float)sm[k][2]};
            write_tum(o->smoothed_trajectory, ts[k], &p);
        }
    }
    if (o->batch_trajectory != NULL) {
        for (size_t k = 0; k < n; k++) {
            const lslam_pose_t p = {(float)bt[k][0], (float)bt[k][1], (float)bt[k][2]};
            write_tum(o->batch_trajectory, ts[k], &p);
        }
    }
    if (g->n_gps > 0) {
        eval_path_t ep;
        if (eval_path_gps(g->gps, g->n_gps, ts, (const double(*)[3])sm, n, EVAL_MAX_GAP_US, &ep) == 0) {
            r->sm_gps_used = ep.n;
            r->sm_gps_left_out = ep.left_out;
            r->sm_err_mean = ep.aligned_mean;
            r->sm_err_max = ep.aligned_max;
            r->sm_err_raw_mean = ep.raw_mean;
        }
        if (eval_path_gps(g->gps, g->n_gps, ts, (const double(*)[3])fl, n, EVAL_MAX_GAP_US, &ep) == 0) {
            r->lin_err_mean = ep.aligned_mean;
            r->lin_err_raw_mean = ep.raw_mean;
        }
        if (eval_path_gps(g->gps, g->n_gps, ts, (const double(*)[3])bt, n, EVAL_MAX_GAP_US, &ep) == 0) {
            r->bt_err_mean = ep.aligned_mean;
            r->bt_err_raw_mean = ep.raw_mean;
            r->bt_err_median = ep.aligned_median;
            r->bt_err_p90 = ep.aligned_p90;
        }
    } else {
        /* the nodes are the start and the scans with observations, in order */
        size_t k = 1;
        double s1 = 0.0, s2 = 0.0, s3 = 0.0, mx = 0.0;
        size_t cnt = 0;
        for (size_t i = 0; i < g->n_ev && k < n; i++) {
            const log_event_t *e = &g->ev[i];
            if (e->kind != 'O' || e->n_obs == 0) {
                continue;
            }
            if (e->has_truth) {
                const double d1 = hypot(sm[k][0] - e->tx, sm[k][1] - e->ty);
                s1 += d1;
                s2 += hypot(fl[k][0] - e->tx, fl[k][1] - e->ty);
                s3 += hypot(bt[k][0] - e->tx, bt[k][1] - e->ty);
                mx = d1 > mx ? d1 : mx;
                cnt++;
            }
            k++;
        }
        if (cnt > 0) {
            r->sm_err_mean = r->sm_err_raw_mean = s1 / (double)cnt;
            r->sm_err_max = mx;
            r->lin_err_mean = r->lin_err_raw_mean = s2 / (double)cnt;
            r->bt_err_mean = r->bt_err_raw_mean = s3 / (double)cnt;
        }
    }
    /* the picture: the batch path, broken where its nodes are more than EVAL_MAX_GAP_US apart (a
     * line across the gap would be drawn where the vehicle never was) */
    r->bt_path = malloc(2 * n * sizeof(*r->bt_path));
    r->n_bt = 0;
    r->sm_gaps = 0;
    for (size_t k = 0; r->bt_path != NULL && k < n; k++) {
        if (k > 0 && ts[k] - ts[k - 1] > EVAL_MAX_GAP_US) {
            r->bt_path[r->n_bt][0] = r->bt_path[r->n_bt][1] = r->bt_path[r->n_bt][2] = NAN;
            r->n_bt++;
            r->sm_gaps++;
        }
        memcpy(r->bt_path[r->n_bt++], bt[k], sizeof(bt[k]));
    }
    free(ts);
    free(sm);
    free(fl);
    free(bt);
    return 0;
}

void run_trace_line(FILE *fp, const lslam_filter_t *f, uint16_t np, int64_t t_us, const lslam_step_report_t *rep,
                    float phi, double nees, const trace_buf_t *b)
{
    for (uint16_t i = 0; i < np; i++) {
        lslam_pose_t p;
        b->dev[i] = lslam_particle_pose(f, i, &p) == LSLAM_OK ? geom_wrap((double)p.phi_rad - (double)phi) : 0.0;
        b->lw[i] = lslam_log_weight(f, i);
        b->par[i] = lslam_particle_parent(f, i);
    }
    trace_write(fp, b, np, t_us, rep, nees);
}

int run_filter(const drive_log_t *g, const run_opts_t *o, lslam_filter_t *f, run_result_t *r)
{
    memset(r, 0, sizeof(*r));
    r->ospa_m = r->feat_err_aligned_mean = NAN;
    r->assoc = (eval_assoc_t){NAN, NAN, 0, 0, 0};
    const log_meta_t *m = &g->meta;
    const lslam_pose_t start = {(float)m->start_x, (float)m->start_y, (float)m->start_phi};
    lslam_status_t st = lslam_init(f, &o->prm, &start, o->seed);
    if (st != LSLAM_OK) {
        char why[200];
        describe_params_error(why, sizeof(why), &o->prm, st);
        snprintf(r->err, sizeof(r->err), "the filter refused its set-up: %s", why);
        return -1;
    }
    const keep_opts_t *kp = o->keep;
    if (kp != NULL && kp->map != NULL) {
        lslam_map_error_t why = LSLAM_MAP_OK;
        st = lslam_map_load(f, kp->map, kp->map_len, &why);
        if (st != LSLAM_OK) {
            snprintf(r->err, sizeof(r->err), "the filter cannot start on the map: %s",
                     st == LSLAM_ERR_NUMERIC ? lslam_map_error_str(why)
                     : st == LSLAM_ERR_ARG  ? "lslam-paper keeps no map to start from"
                                            : lslam_status_str(st));
            return -1;
        }
    }
    if (kp != NULL && kp->spread_m > 0.0) {
        const double cx = m->start_x + kp->spread_off[0], cy = m->start_y + kp->spread_off[1];
        const float lo[3] = {(float)(cx - kp->spread_m), (float)(cy - kp->spread_m), (float)-kp->spread_turn_rad};
        const float hi[3] = {(float)(cx + kp->spread_m), (float)(cy + kp->spread_m), (float)kp->spread_turn_rad};
        if (lslam_spread(f, lo, hi) != LSLAM_OK) {
            snprintf(r->err, sizeof(r->err), "the filter refused the spread start");
            return -1;
        }
    }
    size_t first_event = 0;
    if (kp != NULL && kp->resume != NULL) {
        lslam_ckpt_error_t why = LSLAM_CKPT_OK;
        st = lslam_checkpoint_restore(f, kp->resume + RUN_CKPT_HEAD, kp->resume_len - RUN_CKPT_HEAD, &why);
        if (st != LSLAM_OK || kp->resume_next >= g->n_ev) {
            snprintf(r->err, sizeof(r->err), "the checkpoint cannot go on here: %s",
                     st != LSLAM_OK ? lslam_ckpt_error_str(why) : "it is at this log's end or past it (nothing left)");
            return -1;
        }
        if (o->prm.kind != f->prm.kind || o->prm.n_particles != f->prm.n_particles) {
            snprintf(r->err, sizeof(r->err), "the checkpoint is of %s with %u particles, not the run asked for",
                     lslam_filter_name(f->prm.kind), (unsigned)f->prm.n_particles);
            return -1;
        }
        first_event = (size_t)kp->resume_next;
        f->prm.localise = o->prm.localise; /* --localise: on from here without new landmarks */
    }
    size_t n_scans = 0;
    for (size_t i = 0; i < g->n_ev; i++) {
        n_scans += g->ev[i].kind == 'O';
    }
    r->step_ms = calloc(n_scans + 1, sizeof(double));
    r->est = calloc(n_scans + 1, sizeof(*r->est));
    r->t_us = calloc(n_scans + 1, sizeof(*r->t_us));
    r->tru = calloc(n_scans + 1, sizeof(*r->tru));
    double *nees = calloc(n_scans + 1, sizeof(double));
    double *perr = calloc(n_scans + 1, sizeof(double)); /* |estimate - truth| at the steps with truth */
    uint8_t *truth_at = calloc(n_scans + 1, 1);
    if (r->step_ms == NULL || r->est == NULL || r->t_us == NULL || r->tru == NULL || nees == NULL || perr == NULL ||
        truth_at == NULL) {
        free(nees);
        free(perr);
        free(truth_at);
        snprintf(r->err, sizeof(r->err), "out of memory");
        return -1;
    }
    trace_t tr;
    memset(&tr, 0, sizeof(tr));
    if (o->smooth && trace_init(&tr, g, o->prm.n_particles) != 0) {
        free(nees);
        snprintf(r->err, sizeof(r->err), "out of memory (lineage trace)");
        return -1;
    }
    /* every sample goes through the runner, as onboard (window 0: the log is in time order, so
     * each push is fed at once and event i is the sample just fed) */
    lslam_runner_t *rn = calloc(1, sizeof(*rn));
    if (rn == NULL || lslam_runner_init(rn, f, 0) != LSLAM_OK) {
        free(rn);
        free(nees);
        trace_free(&tr);
        snprintf(r->err, sizeof(r->err), "out of memory (runner)");
        return -1;
    }
    double acc = 0.0;
    double total = 0.0;
    double err_sum = 0.0;
    double nees_sum = 0.0;
    size_t err_n = 0;
    size_t resampled = 0;
    float held_v = 0.0f, held_s = 0.0f; /* the log's last control (heading oracle) */
    int have_control = 0;
    int fail = 0;
    /* per-step instruction counts under callgrind (scripts/step-instructions.sh sets
     * LSLAM_STEP_DUMPS and runs with --collect-atstart=no): only the runner and the filter are
     * collected, one dump after each scan step; native runs skip this */
    const int dumps = getenv("LSLAM_STEP_DUMPS") != NULL && RUNNING_ON_VALGRIND;
    /* with the dumps, what each scan step did (scripts/step-instructions.sh joins it to the counts) */
    FILE *step_info = dumps && getenv("LSLAM_STEP_INFO") != NULL ? fopen(getenv("LSLAM_STEP_INFO"), "w") : NULL;
    lslam_counters_t c_prev = *lslam_counters(f);
    uint32_t dup_prev = 0;
    /* a simulated log's truth of the association: (filter landmark, true landmark) per observation */
    static uint16_t fed_of[LSLAM_MAX_OBS];
    uint16_t n_fed = 0;
    const size_t cap_pairs = g->n_lm > 0 ? g->n_obs : 0;
    uint32_t(*pairs)[2] = cap_pairs ? malloc(cap_pairs * sizeof(*pairs)) : NULL;
    const size_t cap_every = cap_pairs * o->prm.n_particles; /* every particle's record, for what each landmark stands for */
    uint32_t(*every)[2] = cap_every ? malloc(cap_every * sizeof(*every)) : NULL;
    size_t n_pairs = 0, n_every = 0;
    if (cap_pairs > 0 && (pairs == NULL || every == NULL)) {
        snprintf(r->err, sizeof(r->err), "out of memory (the association's truth)");
        fail = 1;
    }
    double head_sum = 0.0;
    unsigned scans_seen = 0;
    trace_buf_t tb = {NULL, NULL, NULL, NULL};
    if (o->trace != NULL) {
        if (trace_buf_alloc(&tb, o->prm.n_particles) != 0) {
            snprintf(r->err, sizeof(r->err), "out of memory (the trace)");
            fail = 1;
        } else {
            eval_trace_header(o->trace);
        }
    }
    for (size_t i = first_event; i < g->n_ev && !fail; i++) {
        const log_event_t *e = &g->ev[i];
        const double t0 = now_s();
        if (dumps) CALLGRIND_TOGGLE_COLLECT;
        const int aided = o->heading_oracle && e->has_truth;
        lslam_status_t pst;
        if (e->kind == 'C') {
            pst = aided ? lslam_runner_push_odometry_aided(rn, e->t_us, e->v_mps, e->u1, (float)e->tphi)
                        : lslam_runner_push_odometry(rn, e->t_us, e->v_mps, e->u1);
            held_v = e->v_mps;
            held_s = e->u1;
            have_control = 1;
        } else {
            /* the oracle integrates up to the scan with the held control and the true heading */
            if (aided && have_control) {
                if (lslam_runner_push_odometry_aided(rn, e->t_us, held_v, held_s, (float)e->tphi) == LSLAM_OK) {
                    (void)lslam_runner_next(rn, NULL);
                }
            }
            const lslam_obs_t *ob = &g->obs[e->obs_first];
            uint16_t nob = e->n_obs;
            if (o->prm.known_association && g->n_lm > 0) {
                /* told which landmark is which, the filter is told the false detections too: a
                 * simulated log marks them with no landmark's id (docs/simulator.md) */
                static lslam_obs_t kept[LSLAM_MAX_OBS];
                nob = 0;
                for (uint16_t q = 0; q < e->n_obs && nob < LSLAM_MAX_OBS; q++) {
                    if (ob[q].id != LSLAM_ID_UNKNOWN) kept[nob++] = ob[q];
                }
                ob = kept;
            }
            /* the observations the filter got, by their index in the log's scan (the truth's) */
            n_fed = nob;
            for (uint16_t q = 0, k = 0; q < e->n_obs && k < nob; q++) {
                if (ob == &g->obs[e->obs_first] || g->obs[e->obs_first + q].id != LSLAM_ID_UNKNOWN) fed_of[k++] = q;
            }
            pst = lslam_runner_push_scan(rn, e->t_us, ob, nob);
        }
        /* the same sample again (a repeated record: the runner drops it as a duplicate): counted,
         * the run goes on */
        if (pst != LSLAM_OK && lslam_runner_counters(rn)->duplicates > dup_prev) {
            dup_prev = lslam_runner_counters(rn)->duplicates;
            r->repeated++;
            if (dumps) CALLGRIND_TOGGLE_COLLECT;
            const double dt = now_s() - t0;
            acc += dt;
            total += dt;
            continue;
        }
        lslam_runner_event_t ev;
        ev.status = pst;
        ev.kind = e->kind == 'C' ? LSLAM_SAMPLE_ODOMETRY : LSLAM_SAMPLE_SCAN;
        if (pst == LSLAM_OK && lslam_runner_next(rn, &ev) != 1) {
            ev.status = LSLAM_ERR_STATE; /* cannot happen with window 0 */
        }
        if (dumps) {
            CALLGRIND_TOGGLE_COLLECT;
            if (e->kind == 'O') CALLGRIND_DUMP_STATS;
        }
        lslam_pose_t est;
        float cov[3];
        lslam_status_t st2 = LSLAM_OK;
        if (ev.kind == LSLAM_SAMPLE_SCAN && ev.status == LSLAM_OK) {
            st2 = lslam_estimate(f, &est, cov);
        }
        const double dt = now_s() - t0;
        acc += dt;
        total += dt;
        if (ev.status != LSLAM_OK || st2 != LSLAM_OK) {
            char what[96] = "";
            if (e->kind == 'C' && o->prm.vehicle.motion == LSLAM_MOTION_RATE)
                snprintf(what, sizeof(what), " (speed %g m/s, yaw rate %g rad/s; limits %g, %g)", (double)e->v_mps,
                         (double)e->u1, (double)o->prm.max_speed_mps, (double)o->prm.max_yaw_rate_rps);
            else if (e->kind == 'C')
                snprintf(what, sizeof(what), " (speed %g m/s, steering %g rad; limits %g, %g)", (double)e->v_mps,
                         (double)e->u1, (double)o->prm.max_speed_mps, (double)o->prm.max_steer_rad);
            snprintf(r->err, sizeof(r->err), "event %zu (t=%lld us): %s: %s%s", i, (long long)e->t_us,
                     e->kind == 'C' ? "lslam_control" : "lslam_observe",
                     lslam_status_str(ev.status != LSLAM_OK ? ev.status : st2), what);
            fail = 1;
            break;
        }
        if (o->smooth) {
            trace_event(&tr, g, i, f);
        }
        if (e->kind == 'C') {
            continue;
        }
        const lslam_step_report_t rep = ev.rep;
        if (pairs != NULL) {
            /* the heaviest particle's association of this scan against the truth's */
            const uint16_t bp = lslam_best_particle(f);
            for (uint16_t k = 0; k < n_fed && n_pairs < cap_pairs; k++) {
                pairs[n_pairs][0] = lslam_obs_landmark(f, bp, k);
                pairs[n_pairs][1] = g->obs[e->obs_first + fed_of[k]].id;
                n_pairs++;
            }
            for (uint16_t q = 0; q < o->prm.n_particles; q++) {
                for (uint16_t k = 0; k < n_fed && n_every < cap_every; k++) {
                    every[n_every][0] = lslam_obs_landmark(f, q, k);
                    every[n_every][1] = g->obs[e->obs_first + fed_of[k]].id;
                    n_every++;
                }
            }
        }
        if (step_info != NULL) {
            const lslam_counters_t *c = lslam_counters(f);
            fprintf(step_info, "%u %u %u %u %u %u\n", (unsigned)rep.n_obs, (unsigned)rep.resampled,
                    (unsigned)(c->matched - c_prev.matched), (unsigned)(c->new_landmarks - c_prev.new_landmarks),
                    (unsigned)(c->reentered - c_prev.reentered), (unsigned)(c->frozen - c_prev.frozen));
            c_prev = *c;
        }
        r->step_ms[r->steps] = acc * 1e3;
        acc = 0.0;
        resampled += rep.resampled;
        r->t_us[r->steps] = e->t_us;
        r->est[r->steps][0] = est.x_m;
        r->est[r->steps][1] = est.y_m;
        r->est[r->steps][2] = est.phi_rad;
        if (o->trajectory != NULL) {
            write_tum(o->trajectory, e->t_us, &est);
        }
        double q_nees = NAN;
        if (e->has_truth) {
            r->tru[r->steps][0] = e->tx;
            r->tru[r->steps][1] = e->ty;
            r->tru[r->steps][2] = e->tphi;
            const double ex = (double)est.x_m - e->tx;
            const double ey = (double)est.y_m - e->ty;
            const double d = sqrt(ex * ex + ey * ey);
            err_sum += d;
            perr[err_n] = d;
            truth_at[r->steps] = 1;
            err_n++;
            const double dh = fabs(geom_wrap((double)est.phi_rad - e->tphi)) * 180.0 / M_PI;
            head_sum += dh;
            if (dh > r->heading_err_max_deg) r->heading_err_max_deg = dh;
            if (d > r->pos_err_max) {
                r->pos_err_max = d;
            }
            r->pos_err_final = d;
            const double det = (double)cov[0] * cov[2] - (double)cov[1] * cov[1];
            if (det > 0.0) {
                const double q = (cov[2] * ex * ex - 2.0 * cov[1] * ex * ey + cov[0] * ey * ey) / det;
                q_nees = q;
                if (isfinite(q)) {
                    nees_sum += q;
                    nees[r->nees_n++] = q;
                }
            }
        }
        if (o->trace != NULL) {
            run_trace_line(o->trace, f, o->prm.n_particles, e->t_us, &rep, est.phi_rad, q_nees, &tb);
        }
        r->steps++;
        scans_seen++;
        if (kp != NULL && kp->checkpoint_every != 0u && scans_seen % kp->checkpoint_every == 0u &&
            run_checkpoint_write(kp->checkpoint, f, NULL, (uint64_t)i + 1u, r->err, sizeof(r->err)) != 0) {
            fail = 1;
            break;
        }
    }
    free(rn);
    trace_buf_free(&tb);
    if (step_info != NULL) {
        fclose(step_info);
    }
    r->assoc = (eval_assoc_t){NAN, NAN, 0, 0, 0};
    if (pairs != NULL && !fail) {
        /* the heaviest particle's map (its confirmed landmarks) judged with its association */
        const uint16_t bm = lslam_best_particle(f);
        const uint16_t nl = lslam_landmark_count(f, bm);
        uint32_t *ids = malloc(((size_t)nl + 1u) * sizeof(*ids));
        size_t ni = 0;
        for (uint16_t l = 0; ids != NULL && l < nl; l++) {
            lslam_landmark_est_t le;
            if (lslam_landmark_get(f, bm, l, &le) == LSLAM_OK && le.confirmed != 0u) ids[ni++] = le.id;
        }
        if (ids == NULL || eval_association((const uint32_t(*)[2])pairs, n_pairs, (const uint32_t(*)[2])every, n_every,
                                            ids, ni, &r->assoc) != 0) {
            snprintf(r->err, sizeof(r->err), "out of memory (the association's truth)");
            fail = 1;
        }
        free(ids);
    }
    free(pairs);
    free(every);
    if (fail) {
        free(nees);
        free(perr);
        free(truth_at);
        trace_free(&tr);
        return -1;
    }
    r->n_traj = r->steps;
    r->total_s = total;
    r->has_truth = err_n > 0;
    r->pos_err_mean = err_n ? err_sum / (double)err_n : NAN;
    r->pos_err_std = err_n ? stats_std(perr, err_n) : NAN; /* over the steps with truth only */
    r->heading_err_mean_deg = err_n ? head_sum / (double)err_n : NAN;
    r->pos_err_aligned_mean = NAN;
    if (err_n >= 3) {
        /* the path rigidly aligned to the truth (Eigen::umeyama): what remains of the error once a
         * wrong start pose is taken out */
        double *src = malloc(2 * err_n * sizeof(double)), *dst = malloc(2 * err_n * sizeof(double));
        size_t na = 0;
        for (size_t k = 0; src != NULL && dst != NULL && k < r->steps; k++) {
            if (!truth_at[k]) continue;
            src[2 * na] = r->est[k][0];
            src[2 * na + 1] = r->est[k][1];
            dst[2 * na] = r->tru[k][0];
            dst[2 * na + 1] = r->tru[k][1];
            na++;
        }
        double R[4], t[2];
        if (src != NULL && dst != NULL && align_rigid_2d(src, dst, na, R, t) == 0) {
            double s = 0.0;
            for (size_t k = 0; k < na; k++) {
                s += hypot(R[0] * src[2 * k] + R[1] * src[2 * k + 1] + t[0] - dst[2 * k],
                           R[2] * src[2 * k] + R[3] * src[2 * k + 1] + t[1] - dst[2 * k + 1]);
            }
            r->pos_err_aligned_mean = s / (double)na;
            memcpy(r->align_R, R, sizeof(R));
            memcpy(r->align_t, t, sizeof(t));
            r->truth_aligned = 1;
        }
        free(src);
        free(dst);
    }
    free(perr);
    free(truth_at);
    r->nees_mean = r->nees_n ? nees_sum / (double)r->nees_n : NAN;
    r->nees_median = stats_times(nees, r->nees_n).median;
    free(nees);
    r->resample_pct = r->steps ? 100.0 * (double)resampled / (double)r->steps : 0.0;
    r->cnt = *lslam_counters(f);
    r->p_detect = o->prm.p_detect;
    r->p_redetect = o->prm.p_redetect;
    r->band_new_scans = o->prm.band_new_scans;
    r->band_new_sep_m = o->prm.band_new_sep_m;
    if (o->smooth) { /* a failure is reported in smooth_err; it does not discard the online run */
        if (run_smooth(g, o, f, &tr, r) != 0 && r->smooth_err[0] == '\0') {
            snprintf(r->smooth_err, sizeof(r->smooth_err), "smoother: failed");
        }
        trace_free(&tr);
    }
    /* the best particle's map, and its error against the true landmarks that were observed */
    const uint16_t best = lslam_best_particle(f);
    const uint16_t nl = lslam_landmark_count(f, best);
    r->map = calloc(nl + 1u, sizeof(*r->map));
    if (r->map == NULL) {
        snprintf(r->err, sizeof(r->err), "out of memory (map)");
        return -1;
    }
    for (uint16_t i = 0; i < nl; i++) {
        lslam_landmark_est_t le;
        if (lslam_landmark_get(f, best, i, &le) == LSLAM_OK && le.confirmed != 0u) { /* the map: not the candidates */
            r->map[r->n_map][0] = le.m[0];
            r->map[r->n_map][1] = le.m[1];
            r->n_map++;
        }
    }
    r->landmarks = r->n_map;
    r->true_landmarks = g->n_lm;
    if (g->n_gps > 0) {
        /* real log: the errors are against GPS; the surveyed landmarks are compared after the
         * path's alignment (docs/datasets.md) */
        eval_path_t ep;
        r->has_gps = 1;
        r->map_err_mean = NAN;
        if (eval_path_gps(g->gps, g->n_gps, r->t_us, (const double(*)[3])r->est, r->steps, EVAL_MAX_GAP_US, &ep) != 0) {
            r->pos_err_mean = r->pos_err_max = r->pos_err_final = NAN;
            r->pos_err_std = r->pos_err_median = r->pos_err_p90 = NAN;
            r->pos_err_raw_mean = r->pos_err_raw_max = r->pos_err_raw_final = r->pos_err_raw_settled_s = NAN;
        } else {
            r->gps_used = ep.n;
            r->pos_err_mean = ep.aligned_mean;
            r->pos_err_max = ep.aligned_max;
            r->pos_err_final = ep.aligned_final;
            r->pos_err_std = ep.aligned_std;
            r->pos_err_median = ep.aligned_median;
            r->pos_err_p90 = ep.aligned_p90;
            r->pos_err_raw_mean = ep.raw_mean;
            r->pos_err_raw_max = ep.raw_max;
            r->pos_err_raw_final = ep.raw_final;
            r->pos_err_raw_settled_s = ep.raw_settled_s;
            memcpy(r->align_R, ep.R, sizeof(ep.R));
            memcpy(r->align_t, ep.t, sizeof(ep.t));
            if (g->n_lm > 0) {
                r->map_total = g->n_lm;
                r->map_err_mean = eval_map(g->lm, g->n_lm, (const double(*)[2])r->map, r->n_map, ep.R, ep.t, 3.0,
                                           &r->map_matched);
            }
        }
        r->feat_err_mean = NAN;
    } else if (g->n_lm > 0) {
        uint8_t *seen = calloc(g->n_lm, 1);
        if (seen == NULL) {
            snprintf(r->err, sizeof(r->err), "out of memory (feature error)");
            return -1;
        }
        for (size_t i = 0; i < g->n_obs; i++) {
            const uint32_t id = g->obs[i].id;
            for (size_t j = 0; j < g->n_lm; j++) {
                if (g->lm[j].id == id) {
                    seen[j] = 1;
                    break;
                }
            }
        }
        double s = 0.0;
        for (size_t j = 0; j < g->n_lm; j++) {
            if (!seen[j]) {
                continue;
            }
            double best_d = INFINITY;
            for (size_t k = 0; k < r->n_map; k++) {
                const double dx = r->map[k][0] - g->lm[j].x;
                const double dy = r->map[k][1] - g->lm[j].y;
                const double d = sqrt(dx * dx + dy * dy);
                if (d < best_d) {
                    best_d = d;
                }
            }
            if (best_d < 5.0) {
                s += best_d;
                r->feat_matched++;
            } else {
                r->feat_missing++;
            }
        }
        /* OSPA of the map against the true landmarks it observed */
        double(*tl)[2] = malloc((g->n_lm + 1) * sizeof(*tl));
        size_t nt = 0;
        for (size_t j = 0; tl != NULL && j < g->n_lm; j++) {
            if (!seen[j]) continue;
            tl[nt][0] = g->lm[j].x;
            tl[nt][1] = g->lm[j].y;
            nt++;
        }
        r->ospa_m = tl != NULL ? eval_ospa((const double(*)[2])tl, nt, (const double(*)[2])r->map, r->n_map, 1.0, 2.0) : NAN;
        /* the map's error with the path's alignment to the truth applied to it (the rotation of an
         * early heading error taken out of the map too): each observed true landmark to the
         * nearest aligned estimate, within 5 m */
        r->feat_err_aligned_mean = NAN;
        log_landmark_t *ol = r->truth_aligned && nt > 0 ? malloc(nt * sizeof(*ol)) : NULL;
        if (ol != NULL) {
            for (size_t j = 0; j < nt; j++) ol[j] = (log_landmark_t){tl[j][0], tl[j][1], (uint32_t)j};
            r->feat_err_aligned_mean = eval_map(ol, nt, (const double(*)[2])r->map, r->n_map, r->align_R, r->align_t,
                                                5.0, &r->feat_aligned_matched);
        }
        free(ol);
        free(tl);
        free(seen);
        r->feat_err_mean = r->feat_matched ? s / (double)r->feat_matched : NAN;
    } else {
        r->feat_err_mean = NAN;
    }
    return 0;
}

void run_dead_reckoning_gps(const drive_log_t *g, double *raw_mean, double *aligned_mean)
{
    *raw_mean = *aligned_mean = NAN;
    double (*path)[3] = NULL;
    size_t n = 0;
    (void)run_dead_reckoning(g, &path, &n);
    int64_t *t = calloc(n + 1, sizeof(int64_t));
    if (path == NULL || t == NULL) {
        free(path);
        free(t);
        return;
    }
    size_t k = 0;
    for (size_t i = 0; i < g->n_ev && k < n; i++) {
        if (g->ev[i].kind == 'O') t[k++] = g->ev[i].t_us;
    }
    eval_path_t ep;
    if (eval_path_gps(g->gps, g->n_gps, t, (const double(*)[3])path, n, EVAL_MAX_GAP_US, &ep) == 0) {
        *raw_mean = ep.raw_mean;
        *aligned_mean = ep.aligned_mean;
    }
    free(path);
    free(t);
}

double run_dead_reckoning(const drive_log_t *g, double (**path)[3], size_t *n_path)
{
    const log_meta_t *m = &g->meta;
    double pose[3] = {m->start_x, m->start_y, m->start_phi};
    double v = 0.0;
    double s = 0.0;
    int have = 0;
    int64_t t = 0;
    double sum = 0.0;
    size_t n = 0;
    double (*out)[3] = NULL;
    size_t cap = 0;
    size_t k = 0;
    if (path != NULL) {
        for (size_t i = 0; i < g->n_ev; i++) {
            cap += g->ev[i].kind == 'O';
        }
        out = calloc(cap + 1, sizeof(*out));
    }
    for (size_t i = 0; i < g->n_ev; i++) {
        const log_event_t *e = &g->ev[i];
        if (have) {
            geom_dr_step(&m->vehicle, pose, v, s, (double)(e->t_us - t) * 1e-6);
        }
        t = e->t_us;
        if (e->kind == 'C') {
            v = e->v_mps;
            s = e->u1;
            have = 1;
        } else {
            if (e->has_truth) {
                sum += hypot(pose[0] - e->tx, pose[1] - e->ty);
                n++;
            }
            if (out != NULL && k < cap) {
                out[k][0] = pose[0];
                out[k][1] = pose[1];
                out[k][2] = pose[2];
                k++;
            }
        }
    }
    if (path != NULL) {
        *path = out;
        *n_path = k;
    }
    return n ? sum / (double)n : NAN;
}
