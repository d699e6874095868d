#include "lslam/model.h"

#include <math.h>
#include <stddef.h>

#define PI_F 3.14159265358979f
#define TWO_PI_F 6.28318530718f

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

float lslam_wrap(float a)
{
    if (a > PI_F || a <= -PI_F) {
        a = fmodf(a + PI_F, TWO_PI_F);
        if (a <= 0.0f) {
            a += TWO_PI_F;
        }
        a -= PI_F;
    }
    return a;
}

lslam_status_t lslam_car_rates(const lslam_car_t *car, float phi, float steer, float g[2], float *w,
                               float dg[5])
{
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

void lslam_rb_to_rel(float d, float b, float phi, float sd, float sb, float z[2], float Q[3])
{
    const float al = phi + b;
    const float c = cosf(al);
    const float s = sinf(al);
    z[0] = d * c;
    z[1] = d * s;
    const float vd = sd * sd;
    const float vt = d * d * sb * sb;
    Q[0] = vd * c * c + vt * s * s;
    Q[1] = (vd - vt) * c * s;
    Q[2] = vd * s * s + vt * c * c;
}

lslam_status_t lslam_rb_predict(const float pose[3], float tx, float ty, float *d, float *b,
                                float Ht[4], float Hx[6])
{
    const float dx = tx - pose[0];
    const float dy = ty - pose[1];
    const float q = dx * dx + dy * dy;
    if (!(q > 1e-6f)) {
        return LSLAM_ERR_SINGULAR;
    }
    const float r = sqrtf(q);
    *d = r;
    *b = lslam_wrap(atan2f(dy, dx) - pose[2]);
    if (Ht != NULL) {
        Ht[0] = dx / r;
        Ht[1] = dy / r;
        Ht[2] = -dy / q;
        Ht[3] = dx / q;
    }
    if (Hx != NULL) {
        Hx[0] = -dx / r;
        Hx[1] = -dy / r;
        Hx[2] = 0.0f;
        Hx[3] = dy / q;
        Hx[4] = -dx / q;
        Hx[5] = -1.0f;
    }
    return LSLAM_OK;
}
