/* Lineage recording and the smoother's motion model (docs/algorithm.md, section 8). */
#include "smooth.h"

#include "geom.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

int trace_init(trace_t *t, const drive_log_t *g, uint16_t np)
{
    memset(t, 0, sizeof(*t));
    t->np = np;
    t->n_ev = g->n_ev;
    t->n_obs = g->n_obs;
    t->phi = malloc(sizeof(float) * (g->n_ev + 1) * np);
    t->xy = malloc(sizeof(float) * 2 * (g->n_ev + 1) * np);
    t->parent = malloc(sizeof(uint16_t) * (g->n_ev + 1) * np);
    t->lm = malloc(sizeof(uint32_t) * (g->n_obs + 1) * np);
    if (t->phi == NULL || t->xy == NULL || t->parent == NULL || t->lm == NULL) {
        trace_free(t);
        return -1;
    }
    for (size_t i = 0; i < g->n_obs * np; i++) {
        t->lm[i] = LSLAM_ID_UNKNOWN;
    }
    return 0;
}

void trace_free(trace_t *t)
{
    free(t->phi);
    free(t->xy);
    free(t->parent);
    free(t->lm);
    memset(t, 0, sizeof(*t));
}

void trace_event(trace_t *t, const drive_log_t *g, size_t e, const lslam_filter_t *f)
{
    if (e >= t->n_ev) {
        return;
    }
    const log_event_t *ev = &g->ev[e];
    for (uint16_t i = 0; i < t->np; i++) {
        lslam_pose_t p;
        if (lslam_particle_pose(f, i, &p) != LSLAM_OK) {
            p.x_m = p.y_m = p.phi_rad = NAN;
        }
        t->phi[e * t->np + i] = p.phi_rad;
        t->xy[2 * (e * t->np + i)] = p.x_m;
        t->xy[2 * (e * t->np + i) + 1] = p.y_m;
        t->parent[e * t->np + i] = ev->kind == 'O' ? lslam_particle_parent(f, i) : i;
        if (ev->kind == 'O') {
            for (uint16_t k = 0; k < ev->n_obs; k++) {
                t->lm[(size_t)(ev->obs_first + k) * t->np + i] = lslam_obs_landmark(f, i, k);
            }
        }
    }
}

/* one interval with a known heading increment dphi: the core's own translation model */
static void motion_given(const lslam_params_t *prm, double phi, double dt, double v, double s, double dphi,
                         int external, double u[2], double Q[3])
{
    float uf[2];
    float qf[3];
    lslam_translation_given(prm, (float)phi, (float)dt, (float)v, (float)s, (float)dphi, external, uf, qf);
    u[0] = uf[0];
    u[1] = uf[1];
    Q[0] = qf[0];
    Q[1] = qf[1];
    Q[2] = qf[2];
}

/* the heading proposal's interval model, the core's own (lslam_proposal_interval): [p, eta]
 * jointly, eta the heading deviation since the last draw; P = cov(p increment), h = {var eta,
 * cov(p, eta)}, in the core's float as the filter has them; U the mean increment */
typedef struct {
    double U[2];
    float P[3], h[3];
} prop_acc_t;

/* one interval into the accumulator; returns the heading increment with the measured controls */
static double motion_proposal(const lslam_params_t *prm, prop_acc_t *a, double phi, double dt, double v, double s)
{
    float du[2];
    float dphi;
    lslam_proposal_interval(prm, (float)phi, (float)dt, (float)v, (float)s, a->P, a->h, du, &dphi);
    a->U[0] += du[0];
    a->U[1] += du[1];
    return dphi;
}

/* odometry of an interval in the frame of its start: mean d = (x, y, phi) and covariance C
 * (row-major 3x3), propagated step by step with the control noise and the slip floor */
typedef struct {
    double d[3], C[9];
} odo_acc_t;

static void odo_step(const lslam_params_t *prm, odo_acc_t *o, double dt, double v, double s)
{
    lslam_motion_rates_t r; /* the core's model, used in double */
    (void)lslam_motion_rates(&prm->vehicle, (float)o->d[2], (float)s, &r);
    const double g[2] = {r.g[0], r.g[1]}, w = r.w, kr[2] = {r.k[0], r.k[1]}, kw = r.kw;
    const double dg[5] = {r.dg[0], r.dg[1], r.dg[2], r.dg[3], r.dg[4]}, dk[2] = {r.dk[0], r.dk[1]};
    /* rates v g + s k, v w + s kw (model.h): F = I + dt d/dphi in the heading column,
     * G = dt d/d(v, s) */
    double F[9] = {1, 0, dt * v * dg[0] + dt * s * dk[0], 0, 1, dt * v * dg[1] + dt * s * dk[1], 0, 0, 1};
    const double G[3][2] = {{dt * g[0], dt * v * dg[2] + dt * kr[0]},
                            {dt * g[1], dt * v * dg[3] + dt * kr[1]},
                            {dt * w, dt * v * dg[4] + dt * kw}};
    const double vv = (double)prm->sigma_v_mps * prm->sigma_v_mps;
    const double su = prm->vehicle.motion == LSLAM_MOTION_RATE ? prm->sigma_omega_rps : prm->sigma_steer_rad;
    const double vs = su * su;
    double T[9], N[9];
    for (int a = 0; a < 3; a++)
        for (int c = 0; c < 3; c++) {
            double x = 0.0;
            for (int k = 0; k < 3; k++) x += F[3 * a + k] * o->C[3 * k + c];
            T[3 * a + c] = x;
        }
    for (int a = 0; a < 3; a++)
        for (int c = 0; c < 3; c++) {
            double x = 0.0;
            for (int k = 0; k < 3; k++) x += T[3 * a + k] * F[3 * c + k];
            N[3 * a + c] = x + vv * G[a][0] * G[c][0] + vs * G[a][1] * G[c][1];
        }
    N[0] += (double)prm->slip_m2ps * dt;
    N[4] += (double)prm->slip_m2ps * dt;
    memcpy(o->C, N, sizeof(N));
    o->d[0] += dt * v * g[0] + dt * s * kr[0];
    o->d[1] += dt * v * g[1] + dt * s * kr[1];
    o->d[2] += dt * v * w + dt * s * kw;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int smooth_lineage(const trace_t *t, const drive_log_t *g, const lslam_params_t *prm, int heading_oracle,
                   uint16_t last, const smooth_opts_t *so, int64_t **t_out, double (**smoothed)[3],
                   double (**filtered)[3], double (**batch)[3], size_t *n_out, smooth_info_t *info, char *err,
                   size_t err_len)
{
    const double t0 = now_s();
    const size_t np = t->np;
    const size_t ne = t->n_ev;
    *t_out = NULL;
    *smoothed = NULL;
    if (filtered != NULL) *filtered = NULL;
    if (batch != NULL) *batch = NULL;
    *n_out = 0;
    memset(info, 0, sizeof(*info));
    if (ne == 0 || last >= np) {
        snprintf(err, err_len, "smoother: empty run or bad particle");
        return -1;
    }
    size_t nodes = 1;
    size_t nobs = 0;
    for (size_t e = 0; e < ne; e++) {
        if (g->ev[e].kind == 'O' && g->ev[e].n_obs > 0) {
            nodes++;
            nobs += g->ev[e].n_obs;
        }
    }
    uint16_t *idx = malloc(sizeof(uint16_t) * ne);
    int64_t *tt = calloc(nodes, sizeof(int64_t));
    double (*sm)[3] = calloc(nodes, sizeof(*sm));
    double (*fl)[3] = calloc(nodes, sizeof(*fl));
    double (*U)[2] = calloc(nodes, sizeof(*U));
    double (*Q)[3] = calloc(nodes, sizeof(*Q));
    double (*p)[2] = calloc(nodes, sizeof(*p));
    smooth_obs_t *ob = calloc(nobs + 1, sizeof(*ob));
    double (*od)[3] = calloc(nodes, sizeof(*od));
    double (*oc)[9] = calloc(nodes, sizeof(*oc));
    batch_obs_t *bo = calloc(nobs + 1, sizeof(*bo));
    double (*bp)[3] = NULL;
    int rc = -1;
    if (idx == NULL || tt == NULL || sm == NULL || fl == NULL || U == NULL || Q == NULL || p == NULL || ob == NULL ||
        od == NULL || oc == NULL || bo == NULL) {
        snprintf(err, err_len, "smoother: out of memory");
        goto out;
    }
    /* the lineage, backwards: after event e the lineage is particle idx[e]; before an
     * observation's resampling it was parent[e][idx[e]] */
    uint16_t cur = last;
    for (size_t e = ne; e-- > 0;) {
        idx[e] = cur;
        if (g->ev[e].kind == 'O') {
            cur = t->parent[e * np + cur];
            if (cur >= np) {
                snprintf(err, err_len, "smoother: bad parent at event %zu", e);
                goto out;
            }
        }
    }
    const int proposal = prm->heading_proposal != 0u && !heading_oracle &&
                         (prm->kind == LSLAM_FILTER_LSLAM || prm->kind == LSLAM_FILTER_LSLAM_EXACT);
    const log_meta_t *m = &g->meta;
    size_t j = 0;
    size_t k_obs = 0;
    tt[0] = g->ev[0].t_us;
    sm[0][0] = fl[0][0] = m->start_x;
    sm[0][1] = fl[0][1] = m->start_y;
    sm[0][2] = fl[0][2] = m->start_phi;
    prop_acc_t acc;
    memset(&acc, 0, sizeof(acc));
    double Ug[2] = {0.0, 0.0}, Qg[3] = {0.0, 0.0, 0.0};
    odo_acc_t oa;
    memset(&oa, 0, sizeof(oa));
    int have = 0;
    double v = 0.0, s = 0.0;
    for (size_t e = 0; e < ne; e++) {
        const log_event_t *ev = &g->ev[e];
        const size_t i = idx[e];
        const double phi_after = t->phi[e * np + i];
        double phi_pre = phi_after; /* the lineage's heading at t_e before the scan's update */
        if (e > 0) {
            const double phi0 = t->phi[(e - 1) * np + idx[e - 1]];
            phi_pre = phi0;
            const double dt = (double)(ev->t_us - g->ev[e - 1].t_us) * 1e-6;
            if (have && dt > 0.0) {
                odo_step(prm, &oa, dt, v, s);
                if (proposal) {
                    phi_pre = phi0 + motion_proposal(prm, &acc, phi0, dt, v, s);
                } else {
                    double u[2], q[3];
                    motion_given(prm, phi0, dt, v, s, geom_wrap(phi_after - phi0), heading_oracle, u, q);
                    Ug[0] += u[0];
                    Ug[1] += u[1];
                    Qg[0] += q[0];
                    Qg[1] += q[1];
                    Qg[2] += q[2];
                }
            }
        }
        if (ev->kind == 'C') {
            v = ev->v_mps;
            s = ev->u1;
            have = 1;
            continue;
        }
        if (ev->n_obs == 0) {
            continue;
        }
        /* close the interval into node j + 1 */
        if (proposal) {
            const double eta = geom_wrap(phi_after - phi_pre);
            const double h[3] = {acc.h[0], acc.h[1], acc.h[2]};
            double P[3] = {acc.P[0], acc.P[1], acc.P[2]};
            if (h[0] > 1e-12) {
                acc.U[0] += h[1] / h[0] * eta;
                acc.U[1] += h[2] / h[0] * eta;
                P[0] -= h[1] * h[1] / h[0];
                P[1] -= h[1] * h[2] / h[0];
                P[2] -= h[2] * h[2] / h[0];
            }
            memcpy(U[j], acc.U, sizeof(acc.U));
            memcpy(Q[j], P, sizeof(P));
            memset(&acc, 0, sizeof(acc));
        } else {
            memcpy(U[j], Ug, sizeof(Ug));
            memcpy(Q[j], Qg, sizeof(Qg));
            Ug[0] = Ug[1] = 0.0;
            Qg[0] = Qg[1] = Qg[2] = 0.0;
        }
        memcpy(od[j], oa.d, sizeof(oa.d));
        memcpy(oc[j], oa.C, sizeof(oa.C));
        memset(&oa, 0, sizeof(oa));
        j++;
        tt[j] = ev->t_us;
        fl[j][0] = t->xy[2 * (e * np + i)];
        fl[j][1] = t->xy[2 * (e * np + i) + 1];
        fl[j][2] = phi_after;
        sm[j][2] = phi_after;
        for (uint16_t k = 0; k < ev->n_obs; k++) {
            const uint32_t id = t->lm[(size_t)(ev->obs_first + k) * np + i];
            if (id == LSLAM_ID_UNKNOWN) {
                continue;
            }
            const lslam_obs_t *o = &g->obs[ev->obs_first + k];
            float z[2], R[3];
            lslam_rb_to_rel(o->range_m, o->bearing_rad, (float)phi_after, prm->sigma_range_m, prm->sigma_bearing_rad,
                            z, R);
            ob[k_obs].node = (uint32_t)j;
            ob[k_obs].lm = id;
            ob[k_obs].z[0] = z[0];
            ob[k_obs].z[1] = z[1];
            ob[k_obs].R[0] = R[0];
            ob[k_obs].R[1] = R[1];
            ob[k_obs].R[2] = R[2];
            bo[k_obs].node = (uint32_t)j;
            bo[k_obs].lm = id;
            bo[k_obs].range = o->range_m;
            bo[k_obs].bearing = o->bearing_rad;
            k_obs++;
        }
    }
    const double prior[2] = {m->start_x, m->start_y};
    size_t n_lm = 0;
    if (smooth_solve(nodes, prior, 1e-6, (const double(*)[2])U, (const double(*)[3])Q, ob, k_obs, p, &n_lm) != 0) {
        snprintf(err, err_len, "smoother: the linear system is singular");
        goto out;
    }
    for (size_t q = 0; q < nodes; q++) {
        sm[q][0] = p[q][0];
        sm[q][1] = p[q][1];
    }
    info->nodes = nodes;
    info->observations = k_obs;
    info->landmarks = n_lm;
    info->solve_s = now_s() - t0;
    if (batch != NULL) {
        const double t1 = now_s();
        bp = calloc(nodes, sizeof(*bp));
        if (bp == NULL) {
            snprintf(err, err_len, "smoother: out of memory");
            goto out;
        }
        memcpy(bp, sm, sizeof(*bp) * nodes);
        const double prior3[3] = {m->start_x, m->start_y, m->start_phi};
        const double bsr = so->sigma_range_m > 0.0 ? so->sigma_range_m : (double)prm->sigma_range_m;
        const double bsb = so->sigma_bearing_rad > 0.0 ? so->sigma_bearing_rad : (double)prm->sigma_bearing_rad;
        if (batch_solve(nodes, prior3, (const double(*)[3])od, (const double(*)[9])oc, bo, k_obs, bsr, bsb,
                        SMOOTH_BATCH_HUBER, SMOOTH_BATCH_ITER, bp, &info->bi) != 0) {
            snprintf(err, err_len, "smoother: the batch system is singular");
            goto out;
        }
        info->batch = 1;
        info->batch_s = now_s() - t1;
        *batch = bp;
        bp = NULL;
    }
    *t_out = tt;
    *smoothed = sm;
    if (filtered != NULL) {
        *filtered = fl;
        fl = NULL;
    }
    *n_out = nodes;
    tt = NULL;
    sm = NULL;
    rc = 0;
out:
    free(idx);
    free(tt);
    free(sm);
    free(fl);
    free(U);
    free(Q);
    free(p);
    free(ob);
    free(od);
    free(oc);
    free(bo);
    free(bp);
    return rc;
}
