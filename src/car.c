/* The planar vehicle: kinematics (the car of paper eq. 1, the rate model (v, omega)) and their
 * noise models as the filters use them - a sampled control, the L-SLAM translation given the
 * heading increment, and the heading proposal's interval model. Every noise model is written once
 * over the common affine form of include/lslam/model.h (lslam_motion_rates), so both motion
 * models share it. One implementation for every filter variant and for the host tools (which
 * call these functions instead of copying them). No filter state here: parameters, a random
 * generator and the measured controls come in as arguments. Pure, O(1). */
#include "lslam/filter.h"

#include <math.h>
#include <stddef.h>

#include "mat.h"
#include "motion.h"

lslam_vehicle_t lslam_car_acfr(void)
{
    const lslam_vehicle_t c = {2.83f, 0.76f, 3.78f, 0.50f, LSLAM_MOTION_CAR};
    return c;
}

lslam_vehicle_t lslam_car_bicycle(float L_m)
{
    const lslam_vehicle_t c = {L_m, 0.0f, 0.0f, 0.0f, LSLAM_MOTION_CAR};
    return c;
}

lslam_vehicle_t lslam_vehicle_rate(float a_m, float b_m)
{
    const lslam_vehicle_t c = {0.0f, 0.0f, a_m, b_m, LSLAM_MOTION_RATE};
    return c;
}

/* eq. 1's rates (lslam_car_rates), inlined into lslam_motion_rates: one call per motion step */
static inline lslam_status_t car_rates(const lslam_vehicle_t *car, float phi, float steer, float g[2], float *w,
                                       float dg[5])
{
    /* outside the model's domain: no motion (every output defined), and the error */
    g[0] = g[1] = *w = 0.0f;
    if (dg != NULL) {
        for (int i = 0; i < 5; i++) {
            dg[i] = 0.0f;
        }
    }
    if (!(fabsf(steer) <= LSLAM_MAX_STEER_RAD)) {
        return LSLAM_ERR_NUMERIC;
    }
    const float T = tanf(steer);
    const float invL = 1.0f / car->L_m;
    const float den = 1.0f - T * car->H_m * invL;
    if (!(den > 0.05f)) {
        return LSLAM_ERR_NUMERIC;
    }
    const float c = 1.0f / den;
    const float sp = sinf(phi);
    const float cp = cosf(phi);
    const float A = car->a_m * sp + car->b_m * cp;
    const float B = car->a_m * cp - car->b_m * sp;
    g[0] = c * (cp - T * invL * A);
    g[1] = c * (sp + T * invL * B);
    *w = c * T * invL;
    if (dg != NULL) {
        const float dT = 1.0f + T * T;
        const float hl = car->H_m * invL;
        dg[0] = -g[1];
        dg[1] = g[0];
        dg[2] = dT * (hl * c * g[0] - c * A * invL);
        dg[3] = dT * (hl * c * g[1] + c * B * invL);
        dg[4] = dT * c * c * invL;
    }
    return LSLAM_OK;
}

lslam_status_t lslam_car_rates(const lslam_vehicle_t *car, float phi, float steer, float g[2], float *w,
                               float dg[5])
{
    return car_rates(car, phi, steer, g, w, dg);
}

lslam_status_t lslam_motion_rates(const lslam_vehicle_t *veh, float phi, float u1, lslam_motion_rates_t *o)
{
    o->k[0] = o->k[1] = o->kw = 0.0f;
    o->dk[0] = o->dk[1] = 0.0f;
    if (veh->motion == LSLAM_MOTION_CAR) {
        return car_rates(veh, phi, u1, o->g, &o->w, o->dg);
    }
    for (int i = 0; i < 5; i++) {
        o->dg[i] = 0.0f;
    }
    o->g[0] = o->g[1] = o->w = 0.0f;
    if (veh->motion != LSLAM_MOTION_RATE || !isfinite(phi) || !isfinite(u1)) {
        return LSLAM_ERR_NUMERIC;
    }
    /* v along the body axis; omega about the centre of rotation, the sensor on a lever (a, b) */
    const float sp = sinf(phi);
    const float cp = cosf(phi);
    o->g[0] = cp;
    o->g[1] = sp;
    o->dg[0] = -sp;
    o->dg[1] = cp;
    o->k[0] = -(veh->a_m * sp + veh->b_m * cp);
    o->k[1] = veh->a_m * cp - veh->b_m * sp;
    o->kw = 1.0f;
    o->dk[0] = -o->k[1];
    o->dk[1] = o->k[0];
    return LSLAM_OK;
}

/* one linear conditioning of d = (dv, du1) ~ N(0, Sigma) on the heading increment, the model
 * linearised at the control (v + lv, u1 + ls): the conditional mean m and covariance C of d, and
 * the rates there (zero outside the model's domain, as lslam_motion_rates); 0 when the point is
 * outside it. Heading increment h = dt (v w(u1) + u1 kw): a = dt (w, v w'(u1) + kw). */
typedef struct {
    lslam_motion_rates_t r;
    float m0, m1, C00, C01, C11;
} lin_cond_t;

static int condition_at(const lslam_params_t *prm, float phi, float dt, float v, float s, float lv, float ls,
                        float dphi, lin_cond_t *o)
{
    const float sl = s + ls;
    const int ok = lslam_motion_rates(&prm->vehicle, phi, sl, &o->r) == LSLAM_OK;
    const lslam_motion_rates_t *r = &o->r;
    const float vl = v + lv;
    const float a0 = dt * r->w;
    const float a1 = dt * vl * r->dg[4] + dt * r->kw;
    const float vv = prm->sigma_v_mps * prm->sigma_v_mps;
    const float su = lslam_sigma_u1(prm);
    const float vs = su * su;
    const float Sa0 = vv * a0;
    const float Sa1 = vs * a1;
    /* the neglected bilinear term dt dv w'(u1) du1 of the heading increment, as noise of eta:
     * without it a near-zero steering makes eta look informative about dv when it is not */
    const float bl = dt * dt * r->dg[4] * r->dg[4] * vv * vs;
    const float saa = a0 * Sa0 + a1 * Sa1 + bl;
    o->m0 = o->m1 = 0.0f;
    o->C00 = vv;
    o->C01 = 0.0f;
    o->C11 = vs;
    if (prm->condition_translation != 0u && saa > 1e-18f) {
        /* eta = dphi - h(lin) + a^T lin: the innovation of the linearisation at lin */
        const float eta = dphi - (dt * vl * r->w + dt * sl * r->kw) + a0 * lv + a1 * ls;
        o->m0 = Sa0 / saa * eta;
        o->m1 = Sa1 / saa * eta;
        o->C00 -= Sa0 * Sa0 / saa;
        o->C01 -= Sa0 * Sa1 / saa;
        o->C11 -= Sa1 * Sa1 / saa;
    }
    return ok;
}

void lslam_translation_given(const lslam_params_t *prm, float phi, float dt, float v, float s, float dphi,
                             int external, float u[2], float Q[3])
{
    /* d | (heading increment) ~ N(m, C) for the control deviation d = (dv, du1) ~ N(0, Sigma),
     * heading increment a^T d, translation B d, linearised at the measured controls. For an
     * increment given from outside (the vehicle's true one), once more at the conditioned
     * controls (one Gauss-Newton step, as an iterated EKF): the measured steering carries the
     * same noise as that increment's residual, and linearising there alone makes a straight
     * drive look like a turn slowed down (a speed bias of about -sigma_v^2 / v). An increment the
     * particle drew from its motion model is independent of the linearisation point: there the
     * first pass is unbiased, and a second would bias it (docs/algorithm.md section 2). The rate
     * model is linear in its controls: both passes agree there. */
    lin_cond_t c;
    float lv = 0.0f;
    float ls = 0.0f;
    const int ok = condition_at(prm, phi, dt, v, s, 0.0f, 0.0f, dphi, &c);
    lin_cond_t c2;
    if (external && ok && prm->condition_translation != 0u &&
        condition_at(prm, phi, dt, v, s, c.m0, c.m1, dphi, &c2)) {
        lv = c.m0;
        ls = c.m1;
        c = c2;
    }
    const lslam_motion_rates_t *r = &c.r;
    const float vl = v + lv;
    const float sl = s + ls;
    /* translation T = dt (v g(u1) + u1 k): B = dT/d(v, u1) */
    const float B[2][2] = {{dt * r->g[0], dt * vl * r->dg[2] + dt * r->k[0]},
                           {dt * r->g[1], dt * vl * r->dg[3] + dt * r->k[1]}};
    const float e0 = c.m0 - lv;
    const float e1 = c.m1 - ls;
    u[0] = dt * vl * r->g[0] + dt * sl * r->k[0] + B[0][0] * e0 + B[0][1] * e1;
    u[1] = dt * vl * r->g[1] + dt * sl * r->k[1] + B[1][0] * e0 + B[1][1] * e1;
    /* Q = B C B^T + slip */
    const float BC00 = B[0][0] * c.C00 + B[0][1] * c.C01;
    const float BC01 = B[0][0] * c.C01 + B[0][1] * c.C11;
    const float BC10 = B[1][0] * c.C00 + B[1][1] * c.C01;
    const float BC11 = B[1][0] * c.C01 + B[1][1] * c.C11;
    const float slip = prm->slip_m2ps * dt;
    Q[0] = BC00 * B[0][0] + BC01 * B[0][1] + slip;
    Q[1] = BC00 * B[1][0] + BC01 * B[1][1];
    Q[2] = BC10 * B[1][0] + BC11 * B[1][1] + slip;
    if (Q[0] < 0.0f) Q[0] = 0.0f; /* rounding of the rank-one difference */
    if (Q[2] < 0.0f) Q[2] = 0.0f;
}

float lslam_heading_motion(const lslam_params_t *prm, lslam_rng_t *rng, float phi, float dt, float v, float s,
                           const float *phi_given, float u[2], float Q[3])
{
    /* the particle's control hypothesis and its heading increment (the sampled part), or the
     * increment to a heading given from outside */
    float dphi;
    if (phi_given != NULL) {
        dphi = wrap_pi(*phi_given - phi);
    } else {
        float vi;
        float si;
        lslam_sample_control(prm, rng, v, s, &vi, &si);
        lslam_motion_rates_t ri;
        (void)lslam_motion_rates(&prm->vehicle, phi, si, &ri);
        dphi = dt * vi * ri.w + dt * si * ri.kw;
    }
    lslam_translation_given(prm, phi, dt, v, s, dphi, phi_given != NULL, u, Q);
    return dphi;
}

/* [p, eta] through F = [[I, G], [0, 1]] (p += G eta): P {xx, xy, yy} of p and h {var eta,
 * cov(px, eta), cov(py, eta)} */
static inline void eta_carry(float G0, float G1, float P[3], float h[3])
{
    P[0] += 2.0f * G0 * h[1] + G0 * G0 * h[0];
    P[1] += G0 * h[2] + G1 * h[1] + G0 * G1 * h[0];
    P[2] += 2.0f * G1 * h[2] + G1 * G1 * h[0];
    h[1] += G0 * h[0];
    h[2] += G1 * h[0];
}

/* lslam_proposal_interval, also giving G = d(translation)/d(eta) */
static void interval_step(const lslam_params_t *prm, float phi, float dt, float v, float s, float P[3], float h[3],
                          float du[2], float *dphi, float G[2])
{
    lslam_motion_rates_t r;
    (void)lslam_motion_rates(&prm->vehicle, phi, s, &r);
    /* F: p += G eta with G = dt d(position rate)/dphi */
    const float G0 = dt * v * r.dg[0] + dt * s * r.dk[0];
    const float G1 = dt * v * r.dg[1] + dt * s * r.dk[1];
    G[0] = G0;
    G[1] = G1;
    eta_carry(G0, G1, P, h);
    /* control noise d ~ N(0, Sigma): translation B d, heading a^T d */
    const float vv = prm->sigma_v_mps * prm->sigma_v_mps;
    const float su = lslam_sigma_u1(prm);
    const float vs = su * su;
    const float B[2][2] = {{dt * r.g[0], dt * v * r.dg[2] + dt * r.k[0]}, {dt * r.g[1], dt * v * r.dg[3] + dt * r.k[1]}};
    const float a0 = dt * r.w;
    const float a1 = dt * v * r.dg[4] + dt * r.kw;
    const float slip = prm->slip_m2ps * dt;
    P[0] += vv * B[0][0] * B[0][0] + vs * B[0][1] * B[0][1] + slip;
    P[1] += vv * B[0][0] * B[1][0] + vs * B[0][1] * B[1][1];
    P[2] += vv * B[1][0] * B[1][0] + vs * B[1][1] * B[1][1] + slip;
    h[1] += vv * B[0][0] * a0 + vs * B[0][1] * a1;
    h[2] += vv * B[1][0] * a0 + vs * B[1][1] * a1;
    h[0] += vv * a0 * a0 + vs * a1 * a1;
    du[0] = dt * v * r.g[0] + dt * s * r.k[0];
    du[1] = dt * v * r.g[1] + dt * s * r.k[1];
    *dphi = dt * v * r.w + dt * s * r.kw;
}

void lslam_proposal_interval(const lslam_params_t *prm, float phi, float dt, float v, float s, float P[3],
                             float h[3], float du[2], float *dphi)
{
    float G[2];
    interval_step(prm, phi, dt, v, s, P, h, du, dphi, G);
}

void lslam_interval_add(const lslam_params_t *prm, lslam_interval_t *iv, float dt, float v, float s)
{
    /* the step at the interval's own heading (the start frame), from its accumulated state: the
     * recursion X <- F X F^T + N started at X = 0 gives the noise part; the prior's part is
     * F_tot X_0 F_tot^T with F_tot = [[I, sum G], [0, 1]] (the F commute), added at the apply */
    float du[2];
    float dphi;
    float G[2];
    interval_step(prm, iv->dphi, dt, v, s, iv->P, iv->h, du, &dphi, G);
    iv->du[0] += du[0];
    iv->du[1] += du[1];
    iv->G[0] += G[0];
    iv->G[1] += G[1];
    iv->dphi += dphi;
    iv->n++;
}

void lslam_interval_apply(const lslam_interval_t *iv, float pose[3], float P[3], float h[3])
{
    const float c = cosf(pose[2]);
    const float sn = sinf(pose[2]);
    /* the prior through F_tot: p += G eta */
    const float G0 = c * iv->G[0] - sn * iv->G[1];
    const float G1 = sn * iv->G[0] + c * iv->G[1];
    eta_carry(G0, G1, P, h);
    /* the interval's own noise, rotated: R A R^T, R a */
    const float *A = iv->P;
    const float cc = c * c;
    const float ss = sn * sn;
    const float cs = c * sn;
    P[0] += cc * A[0] - 2.0f * cs * A[1] + ss * A[2];
    P[1] += cs * (A[0] - A[2]) + (cc - ss) * A[1];
    P[2] += ss * A[0] + 2.0f * cs * A[1] + cc * A[2];
    h[0] += iv->h[0];
    h[1] += c * iv->h[1] - sn * iv->h[2];
    h[2] += sn * iv->h[1] + c * iv->h[2];
    pose[0] += c * iv->du[0] - sn * iv->du[1];
    pose[1] += sn * iv->du[0] + c * iv->du[1];
    pose[2] = wrap_pi(pose[2] + iv->dphi);
}
