/* The 6-DoF models (src/model3.c): the body rotation against Rodrigues' formula in double, the
 * airplane kinematics against eq. 3 written with its Euler angles, no singularity through a
 * vertical loop, orthonormality over a long run, the rigid body on a circle, and the spherical
 * sensor (eqs. 5-8): round trip, covariance against Monte Carlo, Jacobian against finite
 * differences, the singular points refused. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "lslam/model3.h"
#include "lslam/rng.h"

static void rot_d(const double w[3], double E[3][3])
{
    const double t = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    double k[3] = {0, 0, 0};
    if (t > 0) {
        for (int i = 0; i < 3; i++) k[i] = w[i] / t;
    }
    const double K[3][3] = {{0, -k[2], k[1]}, {k[2], 0, -k[0]}, {-k[1], k[0], 0}};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double k2 = 0;
            for (int m = 0; m < 3; m++) k2 += K[i][m] * K[m][j];
            E[i][j] = (i == j) + sin(t) * K[i][j] + (1 - cos(t)) * k2;
        }
}

static double orth_err(const float R[9])
{
    double e = 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double d = 0;
            for (int k = 0; k < 3; k++) d += (double)R[3 * i + k] * R[3 * j + k];
            e = fmax(e, fabs(d - (i == j)));
        }
    const double det = R[0] * ((double)R[4] * R[8] - (double)R[5] * R[7]) - R[1] * ((double)R[3] * R[8] - (double)R[5] * R[6]) +
                       R[2] * ((double)R[3] * R[7] - (double)R[4] * R[6]);
    return fmax(e, fabs(det - 1.0));
}

static void body_rotation_is_rodrigues(void **state)
{
    (void)state;
    lslam_rng_t r;
    lslam_rng_seed(&r, 1);
    for (int trial = 0; trial < 400; trial++) {
        const double scale = trial % 4 == 0 ? 1e-4 : (trial % 4 == 1 ? 0.05 : 1.5);
        const float w[3] = {(float)(scale * lslam_rng_normal(&r)), (float)(scale * lslam_rng_normal(&r)),
                            (float)(scale * lslam_rng_normal(&r))};
        float R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        const double w0[3] = {0.3, -0.2, 0.9};
        double R0[3][3];
        rot_d(w0, R0); /* a start that is not the identity */
        for (int i = 0; i < 9; i++) R[i] = (float)R0[i / 3][i % 3];
        lslam_r3_rotate_body(R, w);
        const double wd[3] = {w[0], w[1], w[2]};
        double E[3][3];
        rot_d(wd, E);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                double v = 0;
                for (int k = 0; k < 3; k++) v += R0[i][k] * E[k][j];
                assert_true(fabs(R[3 * i + j] - v) < 2e-6);
            }
        assert_true(orth_err(R) < 1e-6);
    }
}

static void airplane_step_is_equation_3(void **state)
{
    (void)state;
    lslam_rng_t r;
    lslam_rng_seed(&r, 2);
    float p[3] = {1, 2, 3}, R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    int done = 0;
    for (int k = 0; k < 2000; k++, done++) {
        const float v = 2.0f, wx = (float)(0.5 * lslam_rng_normal(&r)), wy = (float)(0.3 * lslam_rng_normal(&r)), dt = 0.05f;
        float a, b, c;
        lslam_r3_euler(R, &a, &b, &c);
        if (fabs(cos(b)) < 0.1) break; /* eq. 3's angles are singular there (not the model: below) */
        /* eq. 3 with the angles; R_{t-1} RotY RotX with explicit rotation matrices, double */
        const double q[3] = {p[0] + v * cos(b) * cos(c) * dt, p[1] + v * cos(b) * sin(c) * dt, p[2] - v * sin(b) * dt};
        const double ty = wy * dt, tx = wx * dt;
        const double Ry[3][3] = {{cos(ty), 0, sin(ty)}, {0, 1, 0}, {-sin(ty), 0, cos(ty)}};
        const double Rx[3][3] = {{1, 0, 0}, {0, cos(tx), -sin(tx)}, {0, sin(tx), cos(tx)}};
        double A[3][3] = {{0}}, B[3][3] = {{0}};
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                for (int m = 0; m < 3; m++) A[i][j] += R[3 * i + m] * Ry[m][j];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                for (int m = 0; m < 3; m++) B[i][j] += A[i][m] * Rx[m][j];
        assert_int_equal(lslam_airplane_step(p, R, v, wx, wy, dt), LSLAM_OK);
        for (int i = 0; i < 3; i++) {
            assert_true(fabs(p[i] - q[i]) < 1e-4 * (1 + fabs(q[i])));
            for (int j = 0; j < 3; j++) assert_true(fabs(R[3 * i + j] - B[i][j]) < 1e-5);
        }
    }
    assert_true(done > 500);
    const float nan_v = NAN;
    float p0[3] = {p[0], p[1], p[2]};
    assert_int_equal(lslam_airplane_step(p, R, nan_v, 0, 0, 0.1f), LSLAM_ERR_NUMERIC);
    assert_true(p[0] == p0[0] && p[1] == p0[1] && p[2] == p0[2]);
}

/* a vertical loop: pitch rate only, through pitch +-90 deg where eq. 4's angles are singular;
 * the path is a circle of radius v / wy in the X-Z plane and the attitude returns to the start */
static void a_vertical_loop_has_no_singularity(void **state)
{
    (void)state;
    float p[3] = {0, 0, 0}, R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    const float v = 4.0f, wy = -0.5f, dt = 0.001f; /* nose up: negative rotation about body Y (Y left, Z up) */
    const int steps = (int)lround(2 * M_PI / fabs(wy) / dt);
    double zmax = -1e9, zmin = 1e9;
    for (int k = 0; k < steps; k++) {
        assert_int_equal(lslam_airplane_step(p, R, v, 0.0f, wy, dt), LSLAM_OK);
        for (int i = 0; i < 9; i++) assert_true(isfinite(R[i]));
        zmax = fmax(zmax, p[2]);
        zmin = fmin(zmin, p[2]);
        const double rr = v / fabs(wy);
        /* on the circle of centre (0, 0, rr) (or (0, 0, -rr)), radius rr, within the Euler steps' error */
        const double d = fmin(fabs(hypot(p[0], p[2] - rr) - rr), fabs(hypot(p[0], p[2] + rr) - rr));
        assert_true(d < v * dt * 2 + 1e-3 * rr);
        assert_true(fabs(p[1]) < 1e-4);
    }
    assert_true(zmax - zmin > 1.9 * v / fabs(wy)); /* went over the top */
    const float I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    for (int i = 0; i < 9; i++) assert_true(fabs(R[i] - I[i]) < 2e-3);
    assert_true(orth_err(R) < 1e-6);
}

static void orthonormal_over_a_long_run(void **state)
{
    (void)state;
    lslam_rng_t r;
    lslam_rng_seed(&r, 3);
    float p[3] = {0, 0, 0}, R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    for (int k = 0; k < 200000; k++) {
        const float vb[3] = {1.0f, 0.1f, 0.0f};
        const float wb[3] = {(float)lslam_rng_normal(&r), (float)lslam_rng_normal(&r), (float)lslam_rng_normal(&r)};
        assert_int_equal(lslam_rigid_step(p, R, vb, wb, 0.01f), LSLAM_OK);
    }
    print_message("  200000 random body rotations: |R R^T - I|, |det - 1| at most %.2e\n", orth_err(R));
    assert_true(orth_err(R) < 1e-6);
}

/* the rigid body with constant speed and yaw rate drives a circle of radius v / wz */
static void rigid_body_drives_a_circle(void **state)
{
    (void)state;
    float p[3] = {0, 0, 0}, R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    const float vb[3] = {2.0f, 0.0f, 0.5f}, wb[3] = {0.0f, 0.0f, 0.4f};
    const float dt = 0.001f;
    const int steps = (int)lround(M_PI / 0.4 / dt); /* half a turn */
    for (int k = 0; k < steps; k++) assert_int_equal(lslam_rigid_step(p, R, vb, wb, dt), LSLAM_OK);
    /* half a circle: 2 v / wz across, back facing -X; climbing 0.5 m/s the whole time */
    assert_true(fabs(p[0]) < 0.01 && fabs(p[1] - 2 * 2.0 / 0.4) < 0.01);
    assert_true(fabs(p[2] - 0.5 * steps * dt) < 1e-3);
    assert_true(fabs(R[0] + 1.0f) < 1e-3 && fabs(R[8] - 1.0f) < 1e-6);
    const float bad[3] = {INFINITY, 0, 0};
    assert_int_equal(lslam_rigid_step(p, R, bad, wb, dt), LSLAM_ERR_NUMERIC);
}

static void spherical_sensor(void **state)
{
    (void)state;
    lslam_rng_t r;
    lslam_rng_seed(&r, 4);
    /* round trip through eqs. 5-8 from a rotated, moved pose */
    float R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    const float w[3] = {0.4f, -0.7f, 1.1f};
    lslam_r3_rotate_body(R, w);
    const float p[3] = {3.0f, -1.0f, 2.0f};
    for (int trial = 0; trial < 200; trial++) {
        const float d = 1.0f + 10.0f * lslam_rng_uniform(&r), az = 3.0f * (2.0f * lslam_rng_uniform(&r) - 1.0f),
                    el = 1.4f * (2.0f * lslam_rng_uniform(&r) - 1.0f);
        float z[3], Q[6];
        lslam_sph_to_body(d, az, el, 0.1f, 0.05f, 0.05f, z, Q);
        float t[3];
        for (int i = 0; i < 3; i++) t[i] = p[i] + R[3 * i] * z[0] + R[3 * i + 1] * z[1] + R[3 * i + 2] * z[2]; /* eq. 6 */
        float out[3], H[9];
        assert_int_equal(lslam_sph_predict(p, R, t, out, H), LSLAM_OK);
        assert_true(fabs(out[0] - d) < 1e-4 * d && fabs(out[1] - az) < 1e-4 && fabs(out[2] - el) < 1e-4);
        /* Jacobian against central differences */
        for (int j = 0; j < 3; j++) {
            float tp[3] = {t[0], t[1], t[2]}, tm[3] = {t[0], t[1], t[2]};
            const float h = 1e-2f;
            tp[j] += h;
            tm[j] -= h;
            float op[3], om[3];
            assert_int_equal(lslam_sph_predict(p, R, tp, op, NULL), LSLAM_OK);
            assert_int_equal(lslam_sph_predict(p, R, tm, om, NULL), LSLAM_OK);
            for (int i = 0; i < 3; i++) {
                double diff = (double)op[i] - om[i];
                if (i == 1) diff = remainder(diff, 2 * M_PI);
                assert_true(fabs(diff / (2 * h) - H[3 * i + j]) < 2e-3 * (1 + fabs(H[3 * i + j])));
            }
        }
    }
    /* covariance against Monte Carlo (20000 draws): every entry within 5 % of the scale */
    const float d = 8.0f, az = 0.6f, el = 0.4f, sd = 0.1f, sa = 0.05f, se = 0.05f;
    float z0[3], Q[6];
    lslam_sph_to_body(d, az, el, sd, sa, se, z0, Q);
    double m[3] = {0}, C[3][3] = {{0}};
    const int n = 20000;
    for (int k = 0; k < n; k++) {
        float z[3], Qd[6];
        lslam_sph_to_body(d + sd * lslam_rng_normal(&r), az + sa * lslam_rng_normal(&r), el + se * lslam_rng_normal(&r),
                          sd, sa, se, z, Qd);
        for (int i = 0; i < 3; i++) {
            m[i] += (double)(z[i] - z0[i]) / n;
            for (int j = 0; j < 3; j++) C[i][j] += (double)(z[i] - z0[i]) * (z[j] - z0[j]) / n;
        }
    }
    const int idx[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            const double c = C[i][j] - m[i] * m[j];
            assert_true(fabs(c - Q[idx[i][j]]) < 0.05 * sqrt((double)Q[idx[i][i]] * Q[idx[j][j]]));
        }
    /* the singular points */
    float out[3];
    const float I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    const float same[3] = {3.0f, -1.0f, 2.0f}, above[3] = {3.0f, -1.0f, 9.0f};
    assert_int_equal(lslam_sph_predict(p, I, same, out, NULL), LSLAM_ERR_SINGULAR);
    assert_int_equal(lslam_sph_predict(p, I, above, out, NULL), LSLAM_ERR_SINGULAR);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(body_rotation_is_rodrigues),
        cmocka_unit_test(airplane_step_is_equation_3),
        cmocka_unit_test(a_vertical_loop_has_no_singularity),
        cmocka_unit_test(orthonormal_over_a_long_run),
        cmocka_unit_test(rigid_body_drives_a_circle),
        cmocka_unit_test(spherical_sensor),
    };
    return cmocka_run_group_tests_name("model3", tests, NULL, NULL);
}
