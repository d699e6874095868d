/* The car: kinematics (paper eq. 1) and its noise models as the filters use them - a sampled
 * control, the L-SLAM translation given the heading increment, and the heading proposal's
 * interval model. One implementation for every filter variant and for the host tools (which
 * call these functions instead of copying them). No filter state here: parameters, a random
 * generator and the measured controls come in as arguments. Pure, O(1). */
#include "lslam/filter.h"

#include <math.h>
#include <stddef.h>

#include "mat.h"
#include "motion.h"

lslam_car_t lslam_car_acfr(void)
{
    const lslam_car_t c = {2.83f, 0.76f, 3.78f, 0.50f};
    return c;
}

lslam_car_t lslam_car_bicycle(float L_m)
{
    const lslam_car_t c = {L_m, 0.0f, 0.0f, 0.0f};
    return c;
}

lslam_status_t lslam_car_rates(const lslam_car_t *car, float phi, float steer, float g[2], float *w,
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

/* one linear conditioning of d = (dv, ds) ~ N(0, Sigma) on the heading increment, the model
 * linearised at the control (v + lv, s + ls): the conditional mean m and covariance C of d, and the
 * rates there (zero outside the model's domain, as lslam_car_rates); 0 when the point is outside it */
typedef struct {
    float g[2], w, dg[5];
    float m0, m1, C00, C01, C11;
} lin_cond_t;

static int condition_at(const lslam_params_t *prm, float phi, float dt, float v, float s, float lv, float ls,
                        float dphi, lin_cond_t *o)
{
    const int ok = lslam_car_rates(&prm->car, phi, s + ls, o->g, &o->w, o->dg) == LSLAM_OK;
    const float vl = v + lv;
    const float a0 = dt * o->w;
    const float a1 = dt * vl * o->dg[4];
    const float vv = prm->sigma_v_mps * prm->sigma_v_mps;
    const float vs = prm->sigma_steer_rad * prm->sigma_steer_rad;
    const float Sa0 = vv * a0;
    const float Sa1 = vs * a1;
    /* the neglected bilinear term dt dv w'(s) ds of the heading increment, as noise of eta:
     * without it a near-zero steering makes eta look informative about dv when it is not */
    const float r = dt * dt * o->dg[4] * o->dg[4] * vv * vs;
    const float saa = a0 * Sa0 + a1 * Sa1 + r;
    o->m0 = o->m1 = 0.0f;
    o->C00 = vv;
    o->C01 = 0.0f;
    o->C11 = vs;
    if (prm->condition_translation != 0u && saa > 1e-18f) {
        /* eta = dphi - h(lin) + a^T lin: the innovation of the linearisation at lin */
        const float eta = dphi - dt * vl * o->w + a0 * lv + a1 * ls;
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
    /* d | (heading increment) ~ N(m, C) for the control deviation d = (dv, ds) ~ N(0, Sigma),
     * heading increment a^T d, translation B d, linearised at the measured controls. For an
     * increment given from outside (the vehicle's true one), once more at the conditioned
     * controls (one Gauss-Newton step, as an iterated EKF): the measured steering carries the
     * same noise as that increment's residual, and linearising there alone makes a straight
     * drive look like a turn slowed down (a speed bias of about -sigma_v^2 / v). An increment the
     * particle drew from its motion model is independent of the linearisation point: there the
     * first pass is unbiased, and a second would bias it (docs/algorithm.md section 2). */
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
    const float vl = v + lv;
    const float B[2][2] = {{dt * c.g[0], dt * vl * c.dg[2]}, {dt * c.g[1], dt * vl * c.dg[3]}};
    const float e0 = c.m0 - lv;
    const float e1 = c.m1 - ls;
    u[0] = dt * vl * c.g[0] + B[0][0] * e0 + B[0][1] * e1;
    u[1] = dt * vl * c.g[1] + B[1][0] * e0 + B[1][1] * e1;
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
        float gi[2];
        float wi;
        (void)lslam_car_rates(&prm->car, phi, si, gi, &wi, NULL);
        dphi = dt * vi * wi;
    }
    lslam_translation_given(prm, phi, dt, v, s, dphi, phi_given != NULL, u, Q);
    return dphi;
}

void lslam_proposal_interval(const lslam_params_t *prm, float phi, float dt, float v, float s, float P[3],
                             float h[3], float du[2], float *dphi)
{
    float g[2];
    float w;
    float dg[5];
    (void)lslam_car_rates(&prm->car, phi, s, g, &w, dg);
    /* F: p += G eta with G = dt v dg/dphi */
    const float G0 = dt * v * dg[0];
    const float G1 = dt * v * dg[1];
    P[0] += 2.0f * G0 * h[1] + G0 * G0 * h[0];
    P[1] += G0 * h[2] + G1 * h[1] + G0 * G1 * h[0];
    P[2] += 2.0f * G1 * h[2] + G1 * G1 * h[0];
    h[1] += G0 * h[0];
    h[2] += G1 * h[0];
    /* control noise d ~ N(0, Sigma): translation B d, heading a^T d */
    const float vv = prm->sigma_v_mps * prm->sigma_v_mps;
    const float vs = prm->sigma_steer_rad * prm->sigma_steer_rad;
    const float B[2][2] = {{dt * g[0], dt * v * dg[2]}, {dt * g[1], dt * v * dg[3]}};
    const float a0 = dt * w;
    const float a1 = dt * v * dg[4];
    const float slip = prm->slip_m2ps * dt;
    P[0] += vv * B[0][0] * B[0][0] + vs * B[0][1] * B[0][1] + slip;
    P[1] += vv * B[0][0] * B[1][0] + vs * B[0][1] * B[1][1];
    P[2] += vv * B[1][0] * B[1][0] + vs * B[1][1] * B[1][1] + slip;
    h[1] += vv * B[0][0] * a0 + vs * B[0][1] * a1;
    h[2] += vv * B[1][0] * a0 + vs * B[1][1] * a1;
    h[0] += vv * a0 * a0 + vs * a1 * a1;
    du[0] = dt * v * g[0];
    du[1] = dt * v * g[1];
    *dphi = dt * v * w;
}
