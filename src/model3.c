/* The 6-DoF models (paper section 2.2; include/lslam/model3.h): rotation matrices, the
 * airplane-like kinematics of eq. 3, a rigid body driven by body-frame rates, the spherical
 * sensor of eqs. 5-8. Pure, O(1), float. */
#include "lslam/model3.h"

#include <math.h>
#include <stddef.h>

#include "mat.h"

void lslam_r3_orthonormalise(float R[9])
{
    /* columns x = R e_x, y = R e_y: x normalised, y made orthogonal to it and normalised, z = x x y */
    float x[3] = {R[0], R[3], R[6]};
    float y[3] = {R[1], R[4], R[7]};
    const float nx = 1.0f / sqrtf(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    for (size_t i = 0; i < 3u; i++) {
        x[i] *= nx;
    }
    const float d = x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    for (size_t i = 0; i < 3u; i++) {
        y[i] -= d * x[i];
    }
    const float ny = 1.0f / sqrtf(y[0] * y[0] + y[1] * y[1] + y[2] * y[2]);
    for (size_t i = 0; i < 3u; i++) {
        y[i] *= ny;
    }
    const float z[3] = {x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]};
    for (size_t i = 0; i < 3u; i++) {
        R[3u * i] = x[i];
        R[3u * i + 1u] = y[i];
        R[3u * i + 2u] = z[i];
    }
}

/* exp([w]x) = I + a [w]x + b [w]x^2, a = sin t / t, b = (1 - cos t) / t^2, t = |w| (series below
 * 1e-3 rad, where the float formulas lose their digits) */
static void r3_exp(const float w[3], float E[9])
{
    const float t2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    float a;
    float b;
    if (t2 < 1e-6f) {
        a = 1.0f - t2 / 6.0f;
        b = 0.5f - t2 / 24.0f;
    } else {
        const float t = sqrtf(t2);
        a = sinf(t) / t;
        b = (1.0f - cosf(t)) / t2;
    }
    const float K[9] = {0.0f, -w[2], w[1], w[2], 0.0f, -w[0], -w[1], w[0], 0.0f};
    float K2[9];
    mat3_mul(K, K, K2);
    for (size_t i = 0; i < 9u; i++) {
        E[i] = a * K[i] + b * K2[i];
    }
    E[0] += 1.0f;
    E[4] += 1.0f;
    E[8] += 1.0f;
}

void lslam_r3_rotate_body(float R[9], const float w[3])
{
    float E[9];
    float out[9];
    r3_exp(w, E);
    mat3_mul(R, E, out);
    for (size_t i = 0; i < 9u; i++) {
        R[i] = out[i];
    }
    lslam_r3_orthonormalise(R);
}

void lslam_r3_euler(const float R[9], float *roll, float *pitch, float *yaw)
{
    const float c = atan2f(R[3], R[0]);
    *yaw = c;
    *pitch = atan2f(-R[6], cosf(c) * R[0] + sinf(c) * R[3]);
    *roll = atan2f(R[7], R[8]);
}

static int finite3(const float v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

lslam_status_t lslam_airplane_step(float p[3], float R[9], float v, float wx, float wy, float dt)
{
    if (!isfinite(v) || !isfinite(wx) || !isfinite(wy) || !isfinite(dt)) {
        return LSLAM_ERR_NUMERIC;
    }
    /* translation along the heading at the start of the step (eq. 3 uses R_{t-1}) */
    for (size_t i = 0; i < 3u; i++) {
        p[i] += v * dt * R[3u * i];
    }
    /* R RotY(wy dt) RotX(wx dt): two body rotations, Y first */
    const float ry[3] = {0.0f, wy * dt, 0.0f};
    const float rx[3] = {wx * dt, 0.0f, 0.0f};
    float E[9];
    float A[9];
    float B[9];
    r3_exp(ry, E);
    mat3_mul(R, E, A);
    r3_exp(rx, E);
    mat3_mul(A, E, B);
    for (size_t i = 0; i < 9u; i++) {
        R[i] = B[i];
    }
    lslam_r3_orthonormalise(R);
    return LSLAM_OK;
}

lslam_status_t lslam_rigid_step(float p[3], float R[9], const float vb[3], const float wb[3], float dt)
{
    if (!finite3(vb) || !finite3(wb) || !isfinite(dt)) {
        return LSLAM_ERR_NUMERIC;
    }
    float dp[3];
    mat3_vec(R, vb, dp);
    for (size_t i = 0; i < 3u; i++) {
        p[i] += dt * dp[i];
    }
    const float w[3] = {wb[0] * dt, wb[1] * dt, wb[2] * dt};
    lslam_r3_rotate_body(R, w);
    return LSLAM_OK;
}

void lslam_sph_to_body(float d, float az, float el, float sd, float saz, float sel, float z[3], float Q[6])
{
    const float ca = cosf(az);
    const float sa = sinf(az);
    const float ce = cosf(el);
    const float se = sinf(el);
    z[0] = d * ce * ca;
    z[1] = d * ce * sa;
    z[2] = d * se;
    /* J = d z / d (d, az, el), columns */
    const float J[9] = {ce * ca, -d * ce * sa, -d * se * ca, ce * sa, d * ce * ca, -d * se * sa, se, 0.0f, d * ce};
    const float D[6] = {sd * sd, 0.0f, 0.0f, saz * saz, 0.0f, sel * sel};
    sym3_sandwich(J, D, Q);
}

lslam_status_t lslam_sph_predict(const float p[3], const float R[9], const float t[3], float out[3], float Ht[9])
{
    const float dw[3] = {t[0] - p[0], t[1] - p[1], t[2] - p[2]};
    float q[3];
    mat3_tvec(R, dw, q); /* eq. 8: the body-frame point */
    const float h2 = q[0] * q[0] + q[1] * q[1];
    const float r2 = h2 + q[2] * q[2];
    if (!(r2 > 1e-6f) || !(h2 > 1e-12f)) {
        return LSLAM_ERR_SINGULAR;
    }
    const float r = sqrtf(r2);
    const float h = sqrtf(h2);
    out[0] = r;                        /* eq. 7 */
    out[1] = atan2f(q[1], q[0]);
    out[2] = atan2f(q[2], h);
    if (Ht != NULL) {
        /* d(out)/dq, then d q / d t = R^T */
        const float Jq[9] = {q[0] / r, q[1] / r, q[2] / r, -q[1] / h2, q[0] / h2, 0.0f,
                             -q[0] * q[2] / (r2 * h), -q[1] * q[2] / (r2 * h), h / r2};
        for (size_t i = 0; i < 3u; i++) {
            for (size_t j = 0; j < 3u; j++) {
                /* (Jq R^T)_ij = sum_k Jq_ik R_jk */
                Ht[3u * i + j] = Jq[3u * i] * R[3u * j] + Jq[3u * i + 1u] * R[3u * j + 1u] + Jq[3u * i + 2u] * R[3u * j + 2u];
            }
        }
    }
    return LSLAM_OK;
}
