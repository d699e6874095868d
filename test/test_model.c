/* Models: eq. 1 rates and their derivatives (finite differences), the bicycle special case,
 * eq. 2 and its Jacobians, the first-order covariance of eq. 18 against Monte Carlo, the motion
 * noise of every filter against the linearised model, and the heading proposal's interval
 * model against an EKF written here. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "lslam/lslam.h"
#include "lslam/model.h"
#include "lslam/rng.h"
#include "helpers.h"
#include "internal.h"
#include "mat.h"
#include "motion.h"

static void rates_match_equation_1(void **state)
{
    (void)state;
    const lslam_vehicle_t c = lslam_car_acfr();
    const float phi = 0.7f, s = 0.2f;
    float g[2], w;
    assert_int_equal(lslam_car_rates(&c, phi, s, g, &w, NULL), LSLAM_OK);
    /* eq. 1 written out in double */
    const double T = tan(0.2), L = 2.83, H = 0.76, a = 3.78, b = 0.5, den = 1.0 - T * H / L;
    const double gx = (cos(0.7) - (a * sin(0.7) + b * cos(0.7)) * T / L) / den;
    const double gy = (sin(0.7) + (a * cos(0.7) - b * sin(0.7)) * T / L) / den;
    const double ww = T / (L - H * T);
    assert_float_equal(g[0], gx, 1e-5);
    assert_float_equal(g[1], gy, 1e-5);
    assert_float_equal(w, ww, 1e-6);
}

static void derivatives_match_finite_differences(void **state)
{
    (void)state;
    const lslam_vehicle_t cars[2] = {lslam_car_acfr(), lslam_car_bicycle(4.0f)};
    for (int k = 0; k < 2; k++) {
        for (float phi = -3.0f; phi < 3.1f; phi += 0.9f) {
            for (float s = -0.5f; s < 0.51f; s += 0.25f) {
                float g[2], w, dg[5], gp[2], gm[2], wp, wm;
                assert_int_equal(lslam_car_rates(&cars[k], phi, s, g, &w, dg), LSLAM_OK);
                const float h = 1e-3f;
                lslam_car_rates(&cars[k], phi + h, s, gp, &wp, NULL);
                lslam_car_rates(&cars[k], phi - h, s, gm, &wm, NULL);
                assert_float_equal(dg[0], (gp[0] - gm[0]) / (2 * h), 2e-3);
                assert_float_equal(dg[1], (gp[1] - gm[1]) / (2 * h), 2e-3);
                lslam_car_rates(&cars[k], phi, s + h, gp, &wp, NULL);
                lslam_car_rates(&cars[k], phi, s - h, gm, &wm, NULL);
                assert_float_equal(dg[2], (gp[0] - gm[0]) / (2 * h), 2e-3);
                assert_float_equal(dg[3], (gp[1] - gm[1]) / (2 * h), 2e-3);
                assert_float_equal(dg[4], (wp - wm) / (2 * h), 2e-3);
            }
        }
    }
}

static void bicycle_moves_along_heading(void **state)
{
    (void)state;
    const lslam_vehicle_t c = lslam_car_bicycle(4.0f);
    float g[2], w;
    lslam_car_rates(&c, 1.0f, 0.3f, g, &w, NULL);
    assert_float_equal(g[0], cosf(1.0f), 1e-6);
    assert_float_equal(g[1], sinf(1.0f), 1e-6);
    assert_float_equal(w, tanf(0.3f) / 4.0f, 1e-6);
}

static void steering_out_of_range_is_rejected(void **state)
{
    (void)state;
    const lslam_vehicle_t c = lslam_car_acfr();
    float g[2], w;
    assert_int_equal(lslam_car_rates(&c, 0.0f, 1.3f, g, &w, NULL), LSLAM_ERR_NUMERIC);
    assert_int_equal(lslam_car_rates(&c, 0.0f, NAN, g, &w, NULL), LSLAM_ERR_NUMERIC);
    const lslam_vehicle_t bad = {1.0f, 0.9f, 0.0f, 0.0f, LSLAM_MOTION_CAR}; /* 1 - tan(s) H / L hits zero at s = 0.84 */
    assert_int_equal(lslam_car_rates(&bad, 0.0f, 0.9f, g, &w, NULL), LSLAM_ERR_NUMERIC);
    /* every output is defined on an error (no motion): a caller that goes on reads zeros */
    float dg[5];
    g[0] = g[1] = w = 7.0f;
    for (int i = 0; i < 5; i++) dg[i] = 7.0f;
    assert_int_equal(lslam_car_rates(&bad, 0.0f, 0.9f, g, &w, dg), LSLAM_ERR_NUMERIC);
    assert_true(g[0] == 0.0f && g[1] == 0.0f && w == 0.0f);
    for (int i = 0; i < 5; i++) assert_true(dg[i] == 0.0f);
}

static void range_bearing_and_jacobians(void **state)
{
    (void)state;
    const float pose[3] = {1.0f, -2.0f, 0.4f};
    float d, b, Ht[4], Hx[6];
    assert_int_equal(lslam_rb_predict(pose, 11.0f, 3.0f, &d, &b, Ht, Hx), LSLAM_OK);
    assert_float_equal(d, sqrtf(125.0f), 1e-4);
    assert_float_equal(b, atan2f(5.0f, 10.0f) - 0.4f, 1e-6);
    const float h = 1e-2f;
    float d1, b1, d2, b2;
    lslam_rb_predict(pose, 11.0f + h, 3.0f, &d1, &b1, NULL, NULL);
    lslam_rb_predict(pose, 11.0f - h, 3.0f, &d2, &b2, NULL, NULL);
    assert_float_equal(Ht[0], (d1 - d2) / (2 * h), 1e-3);
    assert_float_equal(Ht[2], (b1 - b2) / (2 * h), 1e-3);
    float p2[3] = {pose[0], pose[1], pose[2] + h};
    lslam_rb_predict(p2, 11.0f, 3.0f, &d1, &b1, NULL, NULL);
    p2[2] = pose[2] - h;
    lslam_rb_predict(p2, 11.0f, 3.0f, &d2, &b2, NULL, NULL);
    assert_float_equal(Hx[5], (b1 - b2) / (2 * h), 1e-3);
    assert_float_equal(Hx[0], -Ht[0], 1e-6);
    assert_int_equal(lslam_rb_predict(pose, 1.0f, -2.0f, &d, &b, NULL, NULL), LSLAM_ERR_SINGULAR);
}

static void cartesian_covariance_matches_monte_carlo(void **state)
{
    (void)state;
    const float d = 20.0f, b = 0.3f, phi = 1.1f, sd = 0.1f, sb = 0.0175f;
    float z[2], Q[3];
    lslam_rb_to_rel(d, b, phi, sd, sb, z, Q);
    assert_float_equal(z[0], d * cosf(phi + b), 1e-5);
    assert_float_equal(z[1], d * sinf(phi + b), 1e-5);
    lslam_rng_t r;
    lslam_rng_seed(&r, 5);
    const int n = 200000;
    double sxx = 0, sxy = 0, syy = 0;
    for (int i = 0; i < n; i++) {
        const double dd = d + sd * lslam_rng_normal(&r);
        const double bb = phi + b + sb * lslam_rng_normal(&r);
        const double x = dd * cos(bb) - z[0], y = dd * sin(bb) - z[1];
        sxx += x * x;
        sxy += x * y;
        syy += y * y;
    }
    /* first order is accurate to O(sb^2) ~ 3e-4 relative; Monte Carlo noise sqrt(2/n) = 0.3 % */
    assert_true(fabs(sxx / n - Q[0]) < 0.02 * (Q[0] + Q[2]));
    assert_true(fabs(sxy / n - Q[1]) < 0.02 * (Q[0] + Q[2]));
    assert_true(fabs(syy / n - Q[2]) < 0.02 * (Q[0] + Q[2]));
}

static void wrap_is_in_half_open_interval(void **state)
{
    (void)state;
    const float pi = 3.14159265f;
    assert_float_equal(lslam_wrap(3.0f * pi), pi, 1e-5);
    assert_float_equal(lslam_wrap(-pi), pi, 1e-5);
    assert_float_equal(lslam_wrap(0.5f), 0.5f, 0);
    for (float a = -50.0f; a < 50.0f; a += 0.37f) {
        const float w = lslam_wrap(a);
        assert_true(w > -pi - 1e-6f && w <= pi + 1e-6f);
        assert_float_equal(sinf(w), sinf(a), 1e-4);
        assert_float_equal(cosf(w), cosf(a), 1e-4);
    }
}

/* eq. 1 in double (the test's own), with derivatives by central differences */
static void car_d(const lslam_vehicle_t *c, double phi, double s, double g[2], double *w)
{
    const double T = tan(s), den = 1.0 - T * c->H_m / c->L_m;
    const double A = c->a_m * sin(phi) + c->b_m * cos(phi), B = c->a_m * cos(phi) - c->b_m * sin(phi);
    g[0] = (cos(phi) - T / c->L_m * A) / den;
    g[1] = (sin(phi) + T / c->L_m * B) / den;
    *w = T / c->L_m / den;
}


/* the rate model (v, omega) in double, the test's own: position rate v (cos, sin) + omega R'(phi)
 * (a, b), heading rate omega */
static void rate_d(const lslam_vehicle_t *c, double phi, double v, double om, double r[3])
{
    r[0] = v * cos(phi) - om * (c->a_m * sin(phi) + c->b_m * cos(phi));
    r[1] = v * sin(phi) + om * (c->a_m * cos(phi) - c->b_m * sin(phi));
    r[2] = om;
}

/* lslam_motion_rates of the rate model: the equations of model.h, its derivatives by central
 * differences; an unknown motion or a non-finite input is refused with every output 0 */
static void rate_model_matches_its_equations(void **state)
{
    (void)state;
    const lslam_vehicle_t c = lslam_vehicle_rate(0.3f, -0.1f);
    for (float phi = -3.0f; phi < 3.1f; phi += 0.7f) {
        for (float om = -2.0f; om < 2.1f; om += 0.8f) {
            const float v = 1.3f;
            lslam_motion_rates_t r;
            assert_int_equal(lslam_motion_rates(&c, phi, om, &r), LSLAM_OK);
            double want[3];
            rate_d(&c, phi, v, om, want);
            assert_float_equal(v * r.g[0] + om * r.k[0], want[0], 1e-5);
            assert_float_equal(v * r.g[1] + om * r.k[1], want[1], 1e-5);
            assert_float_equal(v * r.w + om * r.kw, want[2], 1e-6);
            const double h = 1e-4;
            double rp[3], rm[3];
            rate_d(&c, phi + h, v, om, rp);
            rate_d(&c, phi - h, v, om, rm);
            assert_float_equal(v * r.dg[0] + om * r.dk[0], (rp[0] - rm[0]) / (2 * h), 1e-4);
            assert_float_equal(v * r.dg[1] + om * r.dk[1], (rp[1] - rm[1]) / (2 * h), 1e-4);
            rate_d(&c, phi, v, om + h, rp);
            rate_d(&c, phi, v, om - h, rm);
            /* d/d omega = v dg/du1 + k; d heading / d omega = v dw/du1 + kw */
            assert_float_equal(v * r.dg[2] + r.k[0], (rp[0] - rm[0]) / (2 * h), 1e-4);
            assert_float_equal(v * r.dg[3] + r.k[1], (rp[1] - rm[1]) / (2 * h), 1e-4);
            assert_float_equal(v * r.dg[4] + r.kw, (rp[2] - rm[2]) / (2 * h), 1e-4);
        }
    }
    lslam_vehicle_t bad = c;
    bad.motion = 7u;
    lslam_motion_rates_t r;
    memset(&r, 0x55, sizeof(r));
    assert_int_equal(lslam_motion_rates(&bad, 0.0f, 0.1f, &r), LSLAM_ERR_NUMERIC);
    assert_true(r.g[0] == 0.0f && r.w == 0.0f && r.kw == 0.0f && r.k[1] == 0.0f && r.dg[4] == 0.0f);
    assert_int_equal(lslam_motion_rates(&c, NAN, 0.1f, &r), LSLAM_ERR_NUMERIC);
    assert_int_equal(lslam_motion_rates(&c, 0.0f, INFINITY, &r), LSLAM_ERR_NUMERIC);
    /* the car's through the same call: lslam_car_rates and no per-u1 part */
    const lslam_vehicle_t car = lslam_car_acfr();
    float g[2], w, dg[5];
    lslam_car_rates(&car, 0.4f, 0.2f, g, &w, dg);
    assert_int_equal(lslam_motion_rates(&car, 0.4f, 0.2f, &r), LSLAM_OK);
    assert_true(r.g[0] == g[0] && r.g[1] == g[1] && r.w == w && r.dg[4] == dg[4]);
    assert_true(r.k[0] == 0.0f && r.k[1] == 0.0f && r.kw == 0.0f && r.dk[0] == 0.0f && r.dk[1] == 0.0f);
}

/* where the two models describe the same motion - a car without encoder offset (H = 0) at steering
 * s is a robot with omega = v tan(s) / L and the same sensor offset - they give the same rates and
 * every filter the same estimate: noise-free controls (sigma 0), one particle, a drive with turns
 * both ways */
static void rate_model_agrees_with_the_car(void **state)
{
    (void)state;
    const float L = 2.5f, a = 1.2f, b = 0.3f;
    const lslam_vehicle_t car = {L, 0.0f, a, b, LSLAM_MOTION_CAR};
    const lslam_vehicle_t rob = lslam_vehicle_rate(a, b);
    for (float phi = -2.5f; phi < 2.6f; phi += 1.1f) {
        for (float s = -0.4f; s < 0.41f; s += 0.2f) {
            const float v = 2.0f, om = v * tanf(s) / L;
            lslam_motion_rates_t rc, rr;
            assert_int_equal(lslam_motion_rates(&car, phi, s, &rc), LSLAM_OK);
            assert_int_equal(lslam_motion_rates(&rob, phi, om, &rr), LSLAM_OK);
            assert_float_equal(v * rc.g[0], v * rr.g[0] + om * rr.k[0], 1e-5);
            assert_float_equal(v * rc.g[1], v * rr.g[1] + om * rr.k[1], 1e-5);
            assert_float_equal(v * rc.w, om * rr.kw, 1e-6);
        }
    }
    lslam_filter_t *f = new_filter();
    lslam_filter_t *h = new_filter();
    assert_non_null(f);
    assert_non_null(h);
    const lslam_pose_t start = {1.0f, -1.0f, 0.3f};
    for (int kind = 0; kind < LSLAM_FILTER_COUNT; kind++) {
        lslam_params_t pc, pr;
        lslam_params_default(&pc, (lslam_filter_kind_t)kind);
        pc.n_particles = 1;
        pc.sigma_v_mps = 0.0f;
        pc.sigma_steer_rad = 0.0f;
        pc.sigma_omega_rps = 0.0f;
        pr = pc;
        pc.vehicle = car;
        pr.vehicle = rob;
        assert_int_equal(lslam_init(f, &pc, &start, 1), LSLAM_OK);
        assert_int_equal(lslam_init(h, &pr, &start, 1), LSLAM_OK);
        for (int k = 0; k <= 200; k++) {
            const float s = 0.3f * sinf(0.05f * (float)k), v = 2.0f;
            const int64_t t = (int64_t)k * 25000;
            assert_int_equal(lslam_control(f, t, v, s), LSLAM_OK);
            assert_int_equal(lslam_control(h, t, v, v * tanf(s) / L), LSLAM_OK);
        }
        lslam_pose_t ec, er;
        assert_int_equal(lslam_estimate(f, &ec, NULL), LSLAM_OK);
        assert_int_equal(lslam_estimate(h, &er, NULL), LSLAM_OK);
        print_message("  %s: car (%.4f, %.4f, %.4f), rate (%.4f, %.4f, %.4f)\n", lslam_filter_name((lslam_filter_kind_t)kind),
                      (double)ec.x_m, (double)ec.y_m, (double)ec.phi_rad, (double)er.x_m, (double)er.y_m, (double)er.phi_rad);
        assert_true(hypotf(ec.x_m - start.x_m, ec.y_m - start.y_m) > 5.0f); /* it went somewhere */
        assert_float_equal(ec.x_m, er.x_m, 1e-3);
        assert_float_equal(ec.y_m, er.y_m, 1e-3);
        assert_float_equal(ec.phi_rad, er.phi_rad, 1e-4);
    }
    free(f);
    free(h);
}

/* the rate model is linear in its controls at a fixed heading: the translation given the heading
 * increment dphi = dt omega is exact - the yaw-rate deviation is read off the increment, moves the
 * sensor on its lever arm, and leaves only the speed's noise, Q = dt^2 sigma_v^2 g g^T (+ slip) -
 * for an increment drawn or given from outside alike */
static void rate_model_translation_given_the_heading(void **state)
{
    (void)state;
    lslam_params_t prm;
    lslam_params_default(&prm, LSLAM_FILTER_LSLAM);
    prm.vehicle = lslam_vehicle_rate(0.5f, 0.2f);
    prm.sigma_v_mps = 0.3f;
    prm.sigma_omega_rps = 0.2f;
    prm.slip_m2ps = 0.0f;
    const float dt = 0.05f, v = 1.2f;
    for (float phi = -2.0f; phi < 2.1f; phi += 0.8f) {
        for (int external = 0; external < 2; external++) {
            const float om_true = 0.7f, om_meas = 0.55f;
            float u[2], Q[3];
            lslam_translation_given(&prm, phi, dt, v, om_meas, dt * om_true, external, u, Q);
            double want[3];
            rate_d(&prm.vehicle, phi, v, om_true, want);
            assert_float_equal(u[0], dt * want[0], 1e-6);
            assert_float_equal(u[1], dt * want[1], 1e-6);
            const double sv = (double)dt * prm.sigma_v_mps;
            assert_float_equal(Q[0], sv * sv * cos(phi) * cos(phi), 1e-8);
            assert_float_equal(Q[1], sv * sv * cos(phi) * sin(phi), 1e-8);
            assert_float_equal(Q[2], sv * sv * sin(phi) * sin(phi), 1e-8);
        }
    }
}

/* what the car cannot do: turn on the spot (v = 0, omega != 0) - the sensor, a ahead of the centre
 * of rotation, moves on its circle - and reverse, in every filter (noise-free, one particle); a
 * car given v = 0 does not turn. The yaw-rate limit is the rate model's (the steering's is not) */
static void rate_model_turns_on_the_spot_and_reverses(void **state)
{
    (void)state;
    lslam_filter_t *f = new_filter();
    assert_non_null(f);
    const float a = 0.4f;
    for (int kind = 0; kind < LSLAM_FILTER_COUNT; kind++) {
        lslam_params_t p;
        lslam_params_default(&p, (lslam_filter_kind_t)kind);
        p.n_particles = 1;
        p.sigma_v_mps = p.sigma_omega_rps = 0.0f;
        p.vehicle = lslam_vehicle_rate(a, 0.0f);
        const lslam_pose_t start = {a, 0.0f, 0.0f}; /* the centre of rotation at the origin */
        assert_int_equal(lslam_init(f, &p, &start, 1), LSLAM_OK);
        /* a half turn on the spot at 1.5 rad/s (above the car's steering limit, in rad) */
        const float om = 1.5f, T = (float)M_PI / om;
        const int steps = 400;
        for (int k = 0; k <= steps; k++) {
            assert_int_equal(lslam_control(f, (int64_t)((double)k * T / steps * 1e6), 0.0f, om), LSLAM_OK);
        }
        lslam_pose_t e;
        assert_int_equal(lslam_estimate(f, &e, NULL), LSLAM_OK);
        assert_float_equal(fabsf(lslam_wrap(e.phi_rad - (float)M_PI)), 0.0f, 2e-3);
        /* the sensor went round the centre (first-order steps of 7.9 mrad: a few mm along the circle) */
        assert_float_equal(e.x_m, -a, 5e-3);
        assert_float_equal(e.y_m, 0.0f, 5e-3);
        /* then 2 m in reverse: facing -x, moving backwards is +x */
        const int64_t t0 = (int64_t)((double)steps * T / steps * 1e6); /* the last sample's time */
        for (int k = 0; k <= 4; k++) {
            assert_int_equal(lslam_control(f, t0 + k * 500000, -1.0f, 0.0f), LSLAM_OK);
        }
        assert_int_equal(lslam_estimate(f, &e, NULL), LSLAM_OK);
        assert_float_equal(e.x_m, -a + 2.0f, 5e-3);
        assert_float_equal(fabsf(lslam_wrap(e.phi_rad - (float)M_PI)), 0.0f, 2e-3);
        /* limits: the yaw rate's, not the steering's */
        assert_int_equal(lslam_control(f, t0 + 2000001, 0.0f, 2.0f * p.max_yaw_rate_rps), LSLAM_ERR_LIMIT);
        assert_int_equal(lslam_control(f, t0 + 2000001, 0.0f, 1.2f * LSLAM_MAX_STEER_RAD), LSLAM_OK);
    }
    /* the car at v = 0 keeps its heading whatever its steering */
    lslam_params_t p;
    lslam_params_default(&p, LSLAM_FILTER_FASTSLAM1);
    p.n_particles = 1;
    p.sigma_v_mps = p.sigma_steer_rad = 0.0f;
    const lslam_pose_t start = {0.0f, 0.0f, 0.0f};
    assert_int_equal(lslam_init(f, &p, &start, 1), LSLAM_OK);
    assert_int_equal(lslam_control(f, 0, 0.0f, 1.0f), LSLAM_OK);
    assert_int_equal(lslam_control(f, 2000000, 0.0f, 1.0f), LSLAM_OK);
    lslam_pose_t e;
    assert_int_equal(lslam_estimate(f, &e, NULL), LSLAM_OK);
    assert_true(e.phi_rad == 0.0f);
    /* parameters: a motion that does not exist; a rate robot needs no wheelbase */
    lslam_params_default(&p, LSLAM_FILTER_LSLAM);
    p.vehicle = lslam_vehicle_rate(0.1f, 0.0f);
    lslam_param_error_t why;
    assert_int_equal(lslam_params_check(&p, &why), LSLAM_OK);
    p.vehicle.motion = 2u;
    assert_int_equal(lslam_params_check(&p, &why), LSLAM_ERR_CONFIG);
    assert_string_equal(why.field, "vehicle.motion");
    p.vehicle.motion = LSLAM_MOTION_RATE;
    p.max_yaw_rate_rps = 0.0f;
    assert_int_equal(lslam_params_check(&p, &why), LSLAM_ERR_CONFIG);
    assert_string_equal(why.field, "max_yaw_rate_rps");
    p.max_yaw_rate_rps = 10.0f;
    p.sigma_omega_rps = -1.0f;
    assert_int_equal(lslam_params_check(&p, &why), LSLAM_ERR_CONFIG);
    assert_string_equal(why.field, "sigma_omega_rps");
    free(f);
}

/* the motion noise every filter draws or propagates, over 20 control steps from one start:
 * FastSLAM 2.0's Gaussian is the EKF propagation through the bicycle's Jacobians (written here in
 * double; its heading variance the closed form n dt^2 (w^2 sv^2 + (v dw/ds)^2 ss^2)), and
 * FastSLAM 1.0's sampled poses (x, y, phi) and L-SLAM's sampled headings with its conditioned
 * translation (mixture: mean of the particles' covariances + spread of their means) have that
 * covariance. 2000 runs: the sampled variances are within 12 % (the sampling error is 3.2 %, the
 * bilinear term dv ds the linearisation drops adds 3 % to the heading's), correlations within 0.1. */
#define MRUNS 2000
static void motion_spread_matches_the_linearised_model(void **state)
{
    (void)state;
    lslam_filter_t *f = new_filter();
    assert_non_null(f);
    const float v = 3.0f, st = 0.1f, dt = 0.05f;
    const int steps = 20;
    const lslam_pose_t start = {1.0f, 2.0f, 0.5f};
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_FASTSLAM2, 1);
    p.sigma_v_mps = 1.0f;
    p.sigma_steer_rad = 0.02f;
    p.heading_proposal = 0;
    /* FastSLAM 2.0's Gaussian (deterministic) */
    assert_int_equal(lslam_init(f, &p, &start, 1), LSLAM_OK);
    for (int k = 0; k <= steps; k++) assert_int_equal(lslam_control(f, (int64_t)k * 50000, v, st), LSLAM_OK);
    lslam_flush_motion(f); /* the pre-integrated odometry applied: read from the particle itself */
    double G[3][3];
    const float *S = f->particle[0].Ppose;
    const double Gm[3][3] = {{S[0], S[1], S[2]}, {S[1], S[3], S[4]}, {S[2], S[4], S[5]}};
    memcpy(G, Gm, sizeof(G));
    /* closed form of the heading variance (bicycle: w = tan(s) / L) */
    const double T = tan(st), w = T / p.vehicle.L_m, dw = (1 + T * T) / p.vehicle.L_m;
    const double var_phi = steps * dt * dt * (w * w * p.sigma_v_mps * p.sigma_v_mps +
                                              (v * dw) * (v * dw) * p.sigma_steer_rad * p.sigma_steer_rad);
    assert_true(fabs(G[2][2] / var_phi - 1.0) < 0.02);
    /* and the whole Gaussian is the EKF propagation through the bicycle's Jacobians, in double */
    {
        double X[3][3] = {{0}}, ph = start.phi_rad;
        for (int k = 0; k < steps; k++) {
            const double A[3][3] = {{1, 0, -dt * v * sin(ph)}, {0, 1, dt * v * cos(ph)}, {0, 0, 1}};
            const double N[3][2] = {{dt * cos(ph), 0}, {dt * sin(ph), 0}, {dt * w, dt * v * dw}};
            double Y[3][3] = {{0}};
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) {
                    for (int a = 0; a < 3; a++)
                        for (int b = 0; b < 3; b++) Y[i][j] += A[i][a] * X[a][b] * A[j][b];
                    Y[i][j] += N[i][0] * N[j][0] * p.sigma_v_mps * p.sigma_v_mps +
                               N[i][1] * N[j][1] * p.sigma_steer_rad * p.sigma_steer_rad;
                }
            memcpy(X, Y, sizeof(X));
            ph += dt * v * w;
        }
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) assert_true(fabs(G[i][j] - X[i][j]) < 1e-3 * sqrt(X[i][i] * X[j][j]));
    }
    for (int kind = 0; kind < 2; kind++) {
        p.kind = kind == 0 ? LSLAM_FILTER_FASTSLAM1 : LSLAM_FILTER_LSLAM;
        double m[3] = {0, 0, 0}, mm[3][3] = {{0}}, pc[3] = {0, 0, 0};
        for (int run = 0; run < MRUNS; run++) {
            assert_int_equal(lslam_init(f, &p, &start, 100u + (uint64_t)run), LSLAM_OK);
            for (int k = 0; k <= steps; k++) assert_int_equal(lslam_control(f, (int64_t)k * 50000, v, st), LSLAM_OK);
            lslam_flush_motion(f);
            const float *q = f->particle[0].pose;
            const double x[3] = {q[0], q[1], q[2]};
            for (int i = 0; i < 3; i++) {
                m[i] += x[i] / MRUNS;
                for (int j = 0; j < 3; j++) mm[i][j] += x[i] * x[j] / MRUNS;
            }
            float c[3];
            assert_int_equal(lslam_particle_pos_cov(f, 0, c), LSLAM_OK);
            for (int i = 0; i < 3; i++) pc[i] += c[i] / MRUNS;
        }
        double C[3][3];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) C[i][j] = mm[i][j] - m[i] * m[j];
        C[0][0] += pc[0]; /* L-SLAM: the particles' own translation covariance (FastSLAM 1.0: 0) */
        C[0][1] += pc[1];
        C[1][0] += pc[1];
        C[1][1] += pc[2];
        for (int i = 0; i < 3; i++) {
            print_message("  %s: var %d sampled %.4e propagated %.4e\n", lslam_filter_name(p.kind), i, C[i][i], G[i][i]);
            assert_true(fabs(C[i][i] / G[i][i] - 1.0) < 0.12);
            for (int j = 0; j < i; j++) {
                const double rc = C[i][j] / sqrt(C[i][i] * C[j][j]), rg = G[i][j] / sqrt(G[i][i] * G[j][j]);
                assert_true(fabs(rc - rg) < 0.1);
            }
        }
    }
    free(f);
}

/* the pose rate (x, y, phi) of either vehicle at controls (v, u1), in double (the test's own
 * equations: car_d, rate_d) */
static void pose_rate_d(const lslam_vehicle_t *c, double phi, double v, double u1, double r[3])
{
    if (c->motion == LSLAM_MOTION_RATE) {
        rate_d(c, phi, v, u1, r);
        return;
    }
    double g[2], w;
    car_d(c, phi, u1, g, &w);
    r[0] = v * g[0];
    r[1] = v * g[1];
    r[2] = v * w;
}

/* the interval tests' noise (speed 0.5 m/s, steering 0.03 rad, yaw rate 0.08 rad/s, slip) */
static lslam_params_t interval_params(lslam_vehicle_t car)
{
    lslam_params_t prm;
    lslam_params_default(&prm, LSLAM_FILTER_LSLAM);
    prm.sigma_v_mps = 0.5f;
    prm.sigma_steer_rad = 0.03f;
    prm.sigma_omega_rps = 0.08f;
    prm.slip_m2ps = 0.01f;
    prm.vehicle = car;
    return prm;
}

/* the heading proposal's interval model (lslam_proposal_interval) is one EKF step of the
 * Gaussian over [p, eta] (eta: heading deviation from the prediction with the measured
 * controls): F = [[I, dt dr/dphi], [0, 1]], noise [B; a^T] Sigma [B; a^T]^T + slip dt on p,
 * written here in double with the models' derivatives by central differences; for the car and
 * for the rate model (sensor off the centre of rotation) */
static void proposal_interval_matches_an_ekf(void **state)
{
    (void)state;
    for (int veh = 0; veh < 2; veh++) {
        lslam_params_t prm = interval_params(veh == 1 ? lslam_vehicle_rate(0.3f, -0.1f) : lslam_car_acfr());
        const lslam_vehicle_t *c = &prm.vehicle;
        const double su = veh == 1 ? prm.sigma_omega_rps : prm.sigma_steer_rad;
        float P[3] = {0.02f, 0.005f, 0.03f}, h[3] = {0.001f, 0.0f, 0.0f};
        double X[3][3] = {{P[0], P[1], 0}, {P[1], P[2], 0}, {0, 0, h[0]}}; /* [px, py, eta] */
        double phi = 0.4;
        for (int k = 0; k < 30; k++) {
            const double v = veh == 1 && k % 10 < 3 ? 0.0 : 2.0 + 0.1 * k; /* the robot turns on the spot too */
            const double s = (veh == 1 ? 1.0 : 0.2) * sin(0.3 * k), dt = 0.025;
            double r[3], rp[3], rm[3];
            pose_rate_d(c, phi, v, s, r);
            const double e = 1e-6;
            pose_rate_d(c, phi + e, v, s, rp);
            pose_rate_d(c, phi - e, v, s, rm);
            const double G0 = dt * (rp[0] - rm[0]) / (2 * e), G1 = dt * (rp[1] - rm[1]) / (2 * e);
            double N[3][2];
            pose_rate_d(c, phi, v + e, s, rp);
            pose_rate_d(c, phi, v - e, s, rm);
            for (int i = 0; i < 3; i++) N[i][0] = dt * (rp[i] - rm[i]) / (2 * e);
            pose_rate_d(c, phi, v, s + e, rp);
            pose_rate_d(c, phi, v, s - e, rm);
            for (int i = 0; i < 3; i++) N[i][1] = dt * (rp[i] - rm[i]) / (2 * e);
            const double F[3][3] = {{1, 0, G0}, {0, 1, G1}, {0, 0, 1}};
            double Y[3][3] = {{0}};
            const double sv2 = (double)prm.sigma_v_mps * prm.sigma_v_mps, ss2 = su * su;
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) {
                    for (int a = 0; a < 3; a++)
                        for (int b = 0; b < 3; b++) Y[i][j] += F[i][a] * X[a][b] * F[j][b];
                    Y[i][j] += N[i][0] * N[j][0] * sv2 + N[i][1] * N[j][1] * ss2;
                }
            Y[0][0] += prm.slip_m2ps * dt;
            Y[1][1] += prm.slip_m2ps * dt;
            memcpy(X, Y, sizeof(X));
            float du[2], dphi;
            lslam_proposal_interval(&prm, (float)phi, (float)dt, (float)v, (float)s, P, h, du, &dphi);
            const double got[6] = {P[0], P[1], P[2], h[0], h[1], h[2]};
            const double want[6] = {X[0][0], X[0][1], X[1][1], X[2][2], X[0][2], X[1][2]};
            for (int i = 0; i < 6; i++) assert_true(fabs(got[i] - want[i]) < 1e-4 * fabs(want[i]) + 1e-9);
            assert_true(fabs(du[0] - dt * r[0]) < 1e-6 && fabs(du[1] - dt * r[1]) < 1e-6);
            assert_true(fabs(dphi - dt * r[2]) < 1e-7);
            phi += dphi;
        }
        assert_true(h[1] != 0.0f && h[2] != 0.0f);
    }
}

/* the odometry since the last scan pre-integrated once for every particle (lslam_interval_add in
 * the frame of the interval's start heading, lslam_interval_apply rotating it into one particle's)
 * gives what the interval's steps one by one at that particle's headings give: mean, heading,
 * position covariance and the heading deviation's joint terms, from a prior with those joint
 * terms already non-zero (a scan without observations keeps them), for the ACFR car (sensor on a
 * lever arm), a bicycle and the rate model, at headings on both sides of +-pi */
static void pre_integrated_interval_equals_the_steps(void **state)
{
    (void)state;
    for (int veh = 0; veh < 3; veh++) {
        const lslam_params_t prm = interval_params(veh == 0   ? lslam_car_acfr()
                                                   : veh == 1 ? lslam_car_bicycle(4.0f)
                                                              : lslam_vehicle_rate(0.3f, -0.1f));
        const float heads[3] = {0.4f, -2.9f, 3.1f};
        for (int hi = 0; hi < 3; hi++) {
            float seq_pose[3] = {10.0f, -4.0f, heads[hi]};
            float seq_P[3] = {0.02f, 0.005f, 0.03f};
            float seq_h[3] = {0.002f, 0.0004f, -0.0007f};
            float pre_pose[3], pre_P[3], pre_h[3];
            memcpy(pre_pose, seq_pose, sizeof(pre_pose));
            memcpy(pre_P, seq_P, sizeof(pre_P));
            memcpy(pre_h, seq_h, sizeof(pre_h));
            lslam_interval_t iv;
            memset(&iv, 0, sizeof(iv));
            for (int k = 0; k < 40; k++) {
                const float v = veh == 2 && k % 10 < 3 ? 0.0f : 2.0f + 0.1f * (float)k;
                const float u1 = (veh == 2 ? 1.0f : 0.3f) * (0.4f + sinf(0.3f * (float)k));
                const float dt = k % 7 == 3 ? 0.05f : 0.025f;
                float du[2], dphi;
                lslam_proposal_interval(&prm, seq_pose[2], dt, v, u1, seq_P, seq_h, du, &dphi);
                seq_pose[0] += du[0];
                seq_pose[1] += du[1];
                seq_pose[2] = wrap_pi(seq_pose[2] + dphi);
                lslam_interval_add(&prm, &iv, dt, v, u1);
            }
            assert_int_equal(iv.n, 40);
            lslam_interval_apply(&iv, pre_pose, pre_P, pre_h);
            for (int i = 0; i < 2; i++) assert_true(fabsf(pre_pose[i] - seq_pose[i]) < 2e-4f);
            assert_true(fabsf(wrap_pi(pre_pose[2] - seq_pose[2])) < 1e-5f && fabsf(pre_pose[2]) <= LSLAM_PI);
            for (int i = 0; i < 3; i++) {
                assert_true(fabsf(pre_P[i] - seq_P[i]) < 1e-4f * fabsf(seq_P[i]) + 1e-6f);
                assert_true(fabsf(pre_h[i] - seq_h[i]) < 1e-4f * fabsf(seq_h[i]) + 1e-7f);
            }
            /* the prior's joint terms moved too (through F_tot), and the interval turned the vehicle */
            assert_true(fabsf(seq_P[0] - 0.02f) > 1e-3f && fabsf(seq_h[1] - 0.0004f) > 1e-4f);
            assert_true(fabsf(wrap_pi(seq_pose[2] - heads[hi])) > 0.05f);
        }
    }
}

/* the translation given the heading increment (lslam_translation_given) is unbiased, over one
 * interval in the planar-paper regime (3 m/s, sigma_v 0.7 m/s, sigma_s 1 deg, 25 ms), straight and
 * turning, both ways the increment arises: drawn by the particle (its control drawn around the
 * measured one; the first-order conditioning at the measured control) and given from outside (the
 * vehicle's true increment while the measured control carries the noise; relinearised at the
 * conditioned control). The bias along the speed direction, in units of the model's standard
 * deviation there, over 200 000 draws: at most 0.07 measured; 0.20 with the given increment not
 * relinearised, and with the drawn one relinearised too. Through the filter's motion step. */
static void conditioned_translation_is_unbiased(void **state)
{
    (void)state;
    lslam_params_t prm;
    lslam_params_default(&prm, LSLAM_FILTER_LSLAM);
    prm.vehicle = lslam_car_bicycle(2.83f);
    prm.sigma_v_mps = 0.7f;
    prm.sigma_steer_rad = 0.0174533f;
    lslam_rng_t r;
    lslam_rng_seed(&r, 9);
    const float v = 3.0f, dt = 0.025f, phi = 0.3f;
    for (int external = 0; external < 2; external++) {
        for (int turn = 0; turn < 2; turn++) {
            const float s0 = turn ? 0.15f : 0.0f;
            double bias = 0, sd = 0;
            const int n = 200000;
            for (int k = 0; k < n; k++) {
                /* through the filter's motion step (src/motion.h): drawn - the particle draws its
                 * control, replayed here from a copy of the generator; given - the true increment */
                float u[2], Q[3];
                double ut[2];
                if (!external) {
                    lslam_rng_t copy = r;
                    float vi, si;
                    lslam_sample_control(&prm, &copy, v, s0, &vi, &si);
                    float g[2], w;
                    lslam_car_rates(&prm.vehicle, phi, si, g, &w, NULL);
                    ut[0] = dt * vi * g[0];
                    ut[1] = dt * vi * g[1];
                    const float dphi = lslam_heading_motion(&prm, &r, phi, dt, v, s0, NULL, u, Q);
                    assert_true(fabsf(dphi - dt * vi * w) < 1e-6f);
                } else {
                    const float vm = v + prm.sigma_v_mps * lslam_rng_normal(&r);
                    const float sm = s0 + prm.sigma_steer_rad * lslam_rng_normal(&r);
                    float g[2], w;
                    lslam_car_rates(&prm.vehicle, phi, s0, g, &w, NULL);
                    ut[0] = dt * v * g[0];
                    ut[1] = dt * v * g[1];
                    const float given = phi + dt * v * w;
                    (void)lslam_heading_motion(&prm, &r, phi, dt, vm, sm, &given, u, Q);
                }
                const double e = (ut[0] - u[0]) * cos(phi) + (ut[1] - u[1]) * sin(phi); /* along the heading */
                const double q = Q[0] * cos(phi) * cos(phi) + 2 * Q[1] * cos(phi) * sin(phi) + Q[2] * sin(phi) * sin(phi);
                bias += e / n;
                sd += sqrt(q) / n;
            }
            print_message("  increment %s, %s: bias along the heading %.3f sigma\n", external ? "given" : "drawn",
                          turn ? "turning" : "straight", bias / sd);
            assert_true(fabs(bias / sd) < 0.1);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(rates_match_equation_1),
        cmocka_unit_test(derivatives_match_finite_differences),
        cmocka_unit_test(bicycle_moves_along_heading),
        cmocka_unit_test(steering_out_of_range_is_rejected),
        cmocka_unit_test(range_bearing_and_jacobians),
        cmocka_unit_test(cartesian_covariance_matches_monte_carlo),
        cmocka_unit_test(wrap_is_in_half_open_interval),
        cmocka_unit_test(motion_spread_matches_the_linearised_model),
        cmocka_unit_test(proposal_interval_matches_an_ekf),
        cmocka_unit_test(pre_integrated_interval_equals_the_steps),
        cmocka_unit_test(conditioned_translation_is_unbiased),
        cmocka_unit_test(rate_model_matches_its_equations),
        cmocka_unit_test(rate_model_agrees_with_the_car),
        cmocka_unit_test(rate_model_translation_given_the_heading),
        cmocka_unit_test(rate_model_turns_on_the_spot_and_reverses),
    };
    return cmocka_run_group_tests_name("model", tests, NULL, NULL);
}
