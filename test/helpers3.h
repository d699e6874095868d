/* Shared helpers of the 6-DoF tests (test_filter3, test_dense3, test_fastslam3, test_assoc3,
 * test_motion3): a filter on the heap, a start pose, observations ahead of it, and a drive
 * around a ring of landmarks. Needs cmocka.h included before. */
#ifndef LSLAM_TEST_HELPERS3_H
#define LSLAM_TEST_HELPERS3_H

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "lslam/filter3.h"
#include "lslam/model3.h"

static const float k_p0[3] = {1.0f, 2.0f, 3.0f};

static const float k_R0[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};

static inline lslam3_filter_t *new_filter3(void)
{
    lslam3_filter_t *f = calloc(1, sizeof(lslam3_filter_t));
    assert_non_null(f);
    return f;
}

/* a few landmarks ahead of the start, seen from it */
static inline uint16_t some_obs(lslam3_obs_t *o, uint16_t n, uint32_t id0)
{
    for (uint16_t k = 0; k < n; k++) {
        o[k].range_m = 2.0f + 0.1f * (float)k;
        o[k].az_rad = -0.5f + 0.07f * (float)k;
        o[k].el_rad = 0.3f - 0.05f * (float)k;
        o[k].id = id0 + k;
    }
    return n;
}

/* a drive around a ring of landmarks, seen ahead within +-45 deg and 4 m: each leaves the view and
 * comes back a lap later. `R_given`: every particle gets the true rotation (rotation aiding) */
#define RING 24

/* steps k0 .. steps - 1 of the drive (the truth integrated from its start: a drive resumed at
 * k0 sees what the whole drive would) */
static inline void ring_drive_from(lslam3_filter_t *f, int k0, int steps, int aided,
                                   void (*after)(lslam3_filter_t *, int, void *), void *ctx)
{
    const float r = 3.0f, v = 0.5f, dt = 0.2f;
    const float w = v / r; /* yaw rate: the airplane banks 90 deg and pitches */
    float p[3] = {k_p0[0], k_p0[1], k_p0[2]};
    float R[9];
    memcpy(R, k_R0, sizeof(R));
    const float bank[3] = {1.5707963f, 0, 0};
    lslam_r3_rotate_body(R, bank);
    float Rf[9];
    for (int k = 0; k < steps; k++) {
        const int64_t t = (int64_t)k * 200000;
        /* the truth: a level circle (the body Y axis vertical: pitching turns the vehicle) */
        /* turning left, about the centre p0 + r y; the rigid body's velocity noise on all 3 axes */
        const float ua[6] = {v, 0.0f, w, 0, 0, 0};
        const float ur[6] = {v, 0.0f, 0.0f, 0.0f, w, 0.0f};
        const float *u = f->prm.motion == LSLAM3_MOTION_RIGID ? ur : ua;
        memcpy(Rf, R, sizeof(Rf));
        if (k < k0) {
            (void)lslam_airplane_step(p, R, v, 0.0f, w, dt);
            continue;
        }
        if (aided) {
            assert_int_equal(lslam3_control_aided(f, t, u, Rf), LSLAM_OK);
        } else {
            assert_int_equal(lslam3_control(f, t, u), LSLAM_OK);
        }
        lslam3_obs_t obs[LSLAM3_MAX_OBS];
        uint16_t n = 0;
        for (int j = 0; j < RING && n < LSLAM3_MAX_OBS; j++) {
            const float a = 6.2831853f * (float)j / RING;
            const float lm[3] = {k_p0[0] + 4.5f * cosf(a), k_p0[1] + r + 4.5f * sinf(a), k_p0[2] + 0.5f * (float)(j % 3)};
            const float dw[3] = {lm[0] - p[0], lm[1] - p[1], lm[2] - p[2]};
            float b[3];
            for (int i = 0; i < 3; i++) b[i] = R[i] * dw[0] + R[3 + i] * dw[1] + R[6 + i] * dw[2];
            const float rng = sqrtf(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
            const float az = atan2f(b[1], b[0]), el = atan2f(b[2], hypotf(b[0], b[1]));
            if (rng > 4.0f || fabsf(az) > 0.785f || fabsf(el) > 0.785f) continue;
            obs[n].range_m = rng;
            obs[n].az_rad = az;
            obs[n].el_rad = el;
            obs[n].id = (uint32_t)j;
            n++;
        }
        assert_int_equal(lslam3_observe(f, t, obs, n, NULL), LSLAM_OK);
        if (after != NULL) after(f, k, ctx);
        (void)lslam_airplane_step(p, R, v, 0.0f, w, dt);
    }
}

static inline void ring_drive(lslam3_filter_t *f, int steps, int aided, void (*after)(lslam3_filter_t *, int, void *),
                              void *ctx)
{
    ring_drive_from(f, 0, steps, aided, after, ctx);
}

static inline void ring_params(lslam3_params_t *prm, uint32_t variant)
{
    lslam3_params_default(prm);
    prm->kind = variant;
    prm->n_particles = 3;
    prm->known_association = 1;
}

/* the rotation vector of R0^T R (small angles) */
/* the inverse of a 3x3 matrix in double (its adjugate over its determinant) */
static inline void inv3(double A[3][3], double Ai[3][3])
{
    const double det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) - A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                       A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            const int a1 = (a + 1) % 3, a2 = (a + 2) % 3, b1 = (b + 1) % 3, b2 = (b + 2) % 3;
            Ai[b][a] = (A[a1][b1] * A[a2][b2] - A[a1][b2] * A[a2][b1]) / det;
        }
}

static inline void rot_dev(const float R[9], float w[3])
{
    /* R0 = I: the skew part of R */
    w[0] = 0.5f * (R[7] - R[5]);
    w[1] = 0.5f * (R[2] - R[6]);
    w[2] = 0.5f * (R[3] - R[1]);
}

/* ---- a double toolbox for the references: a generator, rotations ------------------------------ */

/* xorshift64 uniform in (0, 1) */
static inline double d_unif(uint64_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return ((double)(*s >> 11) + 0.5) / 9007199254740992.0;
}

/* a standard normal (Box-Muller on two uniforms, in order) */
static inline double d_gauss(uint64_t *s)
{
    const double u0 = d_unif(s);
    const double u1 = d_unif(s);
    return sqrt(-2.0 * log(u0)) * cos(6.283185307179586 * u1);
}

/* C = A B, 3 x 3 row-major */
static inline void d3_mul(const double A[9], const double B[9], double C[9])
{
    double T[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) T[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
    memcpy(C, T, sizeof(T));
}

/* out = R exp([a]x) (Rodrigues; out may be R) */
static inline void d3_turn(const double R[9], const double a[3], double out[9])
{
    const double t = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    const double A = t > 1e-12 ? sin(t) / t : 1.0 - t * t / 6.0;
    const double B = t > 1e-6 ? (1.0 - cos(t)) / (t * t) : 0.5 - t * t / 24.0;
    const double K[9] = {0, -a[2], a[1], a[2], 0, -a[0], -a[1], a[0], 0};
    double K2[9], E[9];
    d3_mul(K, K, K2);
    for (int i = 0; i < 9; i++) E[i] = (i % 4 == 0 ? 1.0 : 0.0) + A * K[i] + B * K2[i];
    d3_mul(R, E, out);
}

/* the rotation vector of a rotation M (log map; atan2, exact near I) */
static inline void d3_log(const double M[9], double a[3])
{
    const double v[3] = {0.5 * (M[7] - M[5]), 0.5 * (M[2] - M[6]), 0.5 * (M[3] - M[1])};
    const double s = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), c = 0.5 * (M[0] + M[4] + M[8] - 1.0);
    const double t = atan2(s, c), k = s > 1e-12 ? t / s : 1.0;
    for (int i = 0; i < 3; i++) a[i] = k * v[i];
}

#endif /* LSLAM_TEST_HELPERS3_H */
