// The exact oracle (notes/algorithm.md section 6). Fix the orientation history (here the true
// heading of a simulated drive, given through lslam_control_aided): translation and landmarks are
// then a linear-Gaussian problem whose exact posterior is one full Kalman filter over
// [p, theta_1 .. theta_n]. This test computes that filter with Eigen in double precision, with its
// own implementation of the model (eq. 1, eq. 18 and the conditioning of the translation on the
// heading increment), and compares:
//  - lslam-exact, and lslam with enough slots and an endless window (no freezing): equal to the
//    oracle up to float rounding;
//  - lslam with 3 slots and a 1-scan window (freezing + covariance intersection at re-entry):
//    conservative, i.e. its robot and landmark covariances are not below the exact ones.
// Tolerances: the core runs in float32 (24-bit mantissa). Positions reach 75 m (ulp 7.6e-6 m) and
// a run makes ~2000 sequential updates; the observed differences of the means stay below 1e-4 m
// (robot 2e-5 m), so the tolerance is 5e-4 m for means and 2 % (+1e-7 m^2) for covariances, below
// any modelling difference: dropping a single observation of the last scan moves the robot by
// 3.4e-3 m (the last check asserts > 2e-3 m, four times the tolerance).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <vector>

#include <Eigen/Dense>

extern "C" {
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "lslam/lslam.h"
}

using Eigen::Matrix2d;
using Eigen::MatrixXd;
using Eigen::Vector2d;
using Eigen::VectorXd;

namespace {

struct Car {
    double L, H, a, b;
};

void rates(const Car &c, double phi, double s, double g[2], double &w, double dg[3])
{
    const double T = std::tan(s), den = 1.0 - T * c.H / c.L, k = 1.0 / den;
    const double A = c.a * std::sin(phi) + c.b * std::cos(phi), B = c.a * std::cos(phi) - c.b * std::sin(phi);
    g[0] = k * (std::cos(phi) - T / c.L * A);
    g[1] = k * (std::sin(phi) + T / c.L * B);
    w = k * T / c.L;
    // derivatives with respect to s, by central differences in double (independent of the core)
    const double h = 1e-6;
    const double Tp = std::tan(s + h), Tm = std::tan(s - h);
    const double kp = 1.0 / (1.0 - Tp * c.H / c.L), km = 1.0 / (1.0 - Tm * c.H / c.L);
    dg[0] = (kp * (std::cos(phi) - Tp / c.L * A) - km * (std::cos(phi) - Tm / c.L * A)) / (2 * h);
    dg[1] = (kp * (std::sin(phi) + Tp / c.L * B) - km * (std::sin(phi) + Tm / c.L * B)) / (2 * h);
    dg[2] = (kp * Tp / c.L - km * Tm / c.L) / (2 * h);
}

double wrap(double a)
{
    while (a > M_PI) a -= 2 * M_PI;
    while (a <= -M_PI) a += 2 * M_PI;
    return a;
}

struct Oracle {
    VectorXd x;
    MatrixXd P;
    std::map<uint32_t, int> index;  // landmark id -> state index
    Oracle() : x(VectorXd::Zero(2)), P(MatrixXd::Zero(2, 2)) {}

    // translation over dt from heading phi with measured (v, s) and the given heading increment
    void predict(const Car &c, double phi, double dphi, double v, double s, double dt, double sv, double ss,
                 bool condition)
    {
        double g[2], w, dg[3];
        rates(c, phi, s, g, w, dg);
        const double a0 = dt * w, a1 = dt * v * dg[2];
        Eigen::Matrix2d B;
        B << dt * g[0], dt * v * dg[0], dt * g[1], dt * v * dg[1];
        Eigen::Matrix2d Sig = Eigen::Vector2d(sv * sv, ss * ss).asDiagonal();
        Eigen::Vector2d a(a0, a1);
        Eigen::Vector2d m = Eigen::Vector2d::Zero();
        Eigen::Matrix2d C = Sig;
        if (condition) {
            const double r = dt * dt * dg[2] * dg[2] * sv * sv * ss * ss;
            const Eigen::Vector2d Sa = Sig * a;
            const double saa = a.dot(Sa) + r;
            const double eta = dphi - dt * v * w;
            m = Sa / saa * eta;
            C = Sig - Sa * Sa.transpose() / saa;
        }
        x.head<2>() += dt * v * Eigen::Vector2d(g[0], g[1]) + B * m;
        P.topLeftCorner<2, 2>() += B * C * B.transpose();
    }

    static void measurement(double d, double b, double phi, double sd, double sb, Vector2d &z, Matrix2d &R)
    {
        const double al = phi + b;
        z << d * std::cos(al), d * std::sin(al);
        Eigen::Matrix2d J;
        J << std::cos(al), -d * std::sin(al), std::sin(al), d * std::cos(al);
        R = J * Eigen::Vector2d(sd * sd, sb * sb).asDiagonal() * J.transpose();
    }

    void add(uint32_t id, const Vector2d &z, const Matrix2d &R)
    {
        const int n = (int)x.size();
        x.conservativeResize(n + 2);
        x.segment<2>(n) = x.head<2>() + z;
        MatrixXd Pn = MatrixXd::Zero(n + 2, n + 2);
        Pn.topLeftCorner(n, n) = P;
        Pn.block(n, 0, 2, n) = P.topRows(2);
        Pn.block(0, n, n, 2) = P.leftCols(2);
        Pn.block<2, 2>(n, n) = P.topLeftCorner<2, 2>() + R;
        P = Pn;
        index[id] = n;
    }

    void update(int i, const Vector2d &z, const Matrix2d &R)
    {
        const int n = (int)x.size();
        MatrixXd H = MatrixXd::Zero(2, n);
        H.leftCols(2) = -Matrix2d::Identity();
        H.block<2, 2>(0, i) = Matrix2d::Identity();
        const Vector2d y = z - H * x;
        const Matrix2d S = H * P * H.transpose() + R;
        const MatrixXd K = P * H.transpose() * S.inverse();
        x += K * y;
        const MatrixXd IKH = MatrixXd::Identity(n, n) - K * H;
        P = IKH * P * IKH.transpose() + K * R * K.transpose();  // Joseph form
    }
};

// a deterministic drive: a loop of 50 m x 20 m with landmarks on both sides, seen twice
struct Drive {
    struct Ev {
        int64_t t;
        char kind;
        float v, s;
        double phi;  // true heading at t
        std::vector<lslam_obs_t> obs;
    };
    std::vector<Ev> ev;
    Car car{2.83, 0.76, 3.78, 0.5};
    double sv = 0.7, ss = 0.0174533, sd = 0.1, sb = 0.0174533;
};

Drive make_drive(uint64_t seed)
{
    Drive d;
    std::vector<Vector2d> lm;
    for (int i = 0; i < 12; i++) {
        lm.emplace_back(-5.0 + 6.0 * i, -6.0 + 0.7 * (i % 3));
        lm.emplace_back(-5.0 + 6.0 * i, 26.0 - 0.5 * (i % 2));
    }
    lm.emplace_back(-12.0, 10.0);
    lm.emplace_back(72.0, 10.0);
    lslam_rng_t rng;
    lslam_rng_seed(&rng, seed);
    double x = 0, y = 0, phi = 0;
    const double dt = 0.025, V = 3.0;
    int64_t t = 0;
    for (int k = 0; k < 4400; k++) {  // 110 s: two laps of the oval
        // steer: straight for 50 m, then a half circle of radius 10 m (left turns)
        const double lap = std::fmod(k * dt * V, 2 * 50.0 + 2 * M_PI * 10.0);
        const double s_true = (lap < 50.0 || (lap > 50.0 + M_PI * 10.0 && lap < 100.0 + M_PI * 10.0))
                                  ? 0.0
                                  : std::atan(d.car.L / 10.0);
        const float vn = (float)(V + d.sv * lslam_rng_normal(&rng));
        const float sn = (float)(s_true + d.ss * lslam_rng_normal(&rng));
        d.ev.push_back({t, 'C', vn, sn, phi, {}});
        double g[2], w, dg[3];
        rates(d.car, phi, s_true, g, w, dg);
        x += dt * V * g[0];
        y += dt * V * g[1];
        phi = wrap(phi + dt * V * w);
        t += 25000;
        if ((k + 1) % 8 == 0) {
            Drive::Ev o{t, 'O', 0, 0, phi, {}};
            for (size_t j = 0; j < lm.size(); j++) {
                const double dx = lm[j].x() - x, dy = lm[j].y() - y, r = std::hypot(dx, dy);
                const double b = wrap(std::atan2(dy, dx) - phi);
                if (r < 29.0 && std::fabs(b) < M_PI / 3) { // noisy ranges stay below max_range_m
                    o.obs.push_back({(float)(r + d.sd * lslam_rng_normal(&rng)),
                                     (float)wrap(b + d.sb * lslam_rng_normal(&rng)), (uint32_t)j});
                }
            }
            d.ev.push_back(o);
        }
    }
    return d;
}

lslam_params_t params_for(const Drive &d, lslam_filter_kind_t kind)
{
    lslam_params_t p;
    lslam_params_default(&p, kind);
    p.n_particles = 1;
    p.car = {(float)d.car.L, (float)d.car.H, (float)d.car.a, (float)d.car.b};
    p.sigma_v_mps = (float)d.sv;
    p.sigma_steer_rad = (float)d.ss;
    p.sigma_range_m = (float)d.sd;
    p.sigma_bearing_rad = (float)d.sb;
    p.known_association = 1;
    p.condition_translation = 1;
    return p;
}

// run the core and the oracle side by side; returns the oracle
Oracle run_both(const Drive &d, lslam_filter_t *f, const lslam_params_t &p, bool use_oracle = true)
{
    const lslam_pose_t start = {0, 0, 0};
    assert_int_equal(lslam_init(f, &p, &start, 1), LSLAM_OK);
    Oracle o;
    double phi_prev = 0.0, v = 0, s = 0;
    int64_t t_prev = 0;
    bool have = false;
    for (const auto &e : d.ev) {
        if (have && e.t > t_prev && use_oracle) {
            // the filter works in float: give the oracle the same heading increment it sees
            const double dphi = wrap((double)(float)e.phi - (double)(float)phi_prev);
            o.predict(d.car, (double)(float)phi_prev, dphi, v, s, (double)(float)((e.t - t_prev) * 1e-6f), d.sv, d.ss,
                      p.condition_translation != 0);
        }
        if (e.kind == 'C') {
            assert_int_equal(lslam_control_aided(f, e.t, e.v, e.s, (float)e.phi), LSLAM_OK);
            v = e.v;
            s = e.s;
            have = true;
        } else {
            assert_int_equal(lslam_control_aided(f, e.t, (float)v, (float)s, (float)e.phi), LSLAM_OK);
            assert_int_equal(lslam_observe(f, e.t, e.obs.data(), (uint16_t)e.obs.size(), nullptr), LSLAM_OK);
            for (int pass = 0; pass < 2 && use_oracle; pass++) {  // updates, then new landmarks
                for (const auto &ob : e.obs) {
                    Vector2d z;
                    Matrix2d R;
                    Oracle::measurement(ob.range_m, ob.bearing_rad, (double)(float)e.phi, d.sd, d.sb, z, R);
                    const bool known = o.index.count(ob.id) != 0;
                    if (pass == 0 && known) o.update(o.index[ob.id], z, R);
                    if (pass == 1 && !known) o.add(ob.id, z, R);
                }
            }
            if (getenv("ORACLE_TRACE") && use_oracle) {
                lslam_pose_t pe;
                lslam_estimate(f, &pe, nullptr);
                printf("trace t=%.1f n=%zu dx=%.3e dy=%.3e\n", e.t * 1e-6, e.obs.size(), pe.x_m - o.x(0), pe.y_m - o.x(1));
            }
        }
        phi_prev = e.phi;
        t_prev = e.t;
    }
    return o;
}

struct Lm {
    float m[2], P[3];
};

std::map<uint32_t, Lm> landmarks_of(const lslam_filter_t *f)
{
    std::map<uint32_t, Lm> out;
    for (uint16_t i = 0; i < lslam_landmark_count(f, 0); i++) {
        lslam_landmark_est_t e;
        lslam_landmark_get(f, 0, i, &e);
        out[e.id] = {{e.m[0], e.m[1]}, {e.P[0], e.P[1], e.P[2]}};
    }
    return out;
}

void compare_equal(const lslam_filter_t *f, const Oracle &o)
{
    lslam_pose_t pose;
    float cov[3];
    assert_int_equal(lslam_estimate(f, &pose, cov), LSLAM_OK);
    assert_true(std::fabs(pose.x_m - o.x(0)) < 5e-4);
    assert_true(std::fabs(pose.y_m - o.x(1)) < 5e-4);
    assert_true(std::fabs(cov[0] - o.P(0, 0)) < 0.02 * o.P(0, 0) + 1e-7);
    assert_true(std::fabs(cov[1] - o.P(0, 1)) < 0.02 * std::sqrt(o.P(0, 0) * o.P(1, 1)) + 1e-7);
    assert_true(std::fabs(cov[2] - o.P(1, 1)) < 0.02 * o.P(1, 1) + 1e-7);
    const auto lms = landmarks_of(f);
    assert_int_equal(lms.size(), o.index.size());
    double worst = 0;
    for (const auto &kv : o.index) {
        const auto it = lms.find(kv.first);
        assert_true(it != lms.end());
        const int i = kv.second;
        const Lm &l = it->second;
        const double dm = std::hypot(l.m[0] - o.x(i), l.m[1] - o.x(i + 1));
        worst = std::fmax(worst, dm);
        if (!(dm < 5e-4)) {
            printf("  landmark %u: core (%.6f, %.6f) oracle (%.6f, %.6f); robot core (%.6f, %.6f) oracle (%.6f, %.6f)\n",
                   kv.first, l.m[0], l.m[1], o.x(i), o.x(i + 1), pose.x_m, pose.y_m, o.x(0), o.x(1));
        }
        assert_true(dm < 5e-4);
        assert_true(std::fabs(l.P[0] - o.P(i, i)) < 0.02 * o.P(i, i) + 1e-7);
        assert_true(std::fabs(l.P[2] - o.P(i + 1, i + 1)) < 0.02 * o.P(i + 1, i + 1) + 1e-7);
    }
    printf("  %zu landmarks; robot |dx| %.2e m; worst landmark mean difference %.2e m\n", lms.size(),
           std::hypot(pose.x_m - o.x(0), pose.y_m - o.x(1)), worst);
}

lslam_filter_t *g_f;

int setup(void **)
{
    g_f = (lslam_filter_t *)std::calloc(1, sizeof(lslam_filter_t));
    return g_f == nullptr;
}

int teardown(void **)
{
    std::free(g_f);
    return 0;
}

void exact_variant_equals_full_kalman_filter(void **)
{
    for (uint64_t seed = 1; seed <= 3; seed++) {
        const Drive d = make_drive(seed);
        for (int cond = 0; cond < 2; cond++) {
            lslam_params_t p = params_for(d, LSLAM_FILTER_LSLAM_EXACT);
            p.condition_translation = (uint8_t)cond;
            const Oracle o = run_both(d, g_f, p);
            compare_equal(g_f, o);
        }
    }
}

void unbounded_lslam_equals_full_kalman_filter(void **)
{
    const Drive d = make_drive(4);
    lslam_params_t p = params_for(d, LSLAM_FILTER_LSLAM);
    p.active_slots = 40;
    p.active_window = 60000;
    const Oracle o = run_both(d, g_f, p);
    assert_int_equal(g_f->cnt.frozen, 0);
    compare_equal(g_f, o);
}

// bounded: P_bounded - P_exact must be positive semi-definite on the robot block and on every
// landmark's marginal (covariance intersection is conservative), at every scan of the run
void bounded_lslam_is_conservative(void **)
{
    const Drive d = make_drive(5);
    lslam_params_t p = params_for(d, LSLAM_FILTER_LSLAM);
    p.active_slots = 3;
    p.active_window = 1;
    const Oracle o = run_both(d, g_f, p);
    assert_true(g_f->cnt.frozen > 50);
    assert_true(g_f->cnt.reentered > 50);
    lslam_pose_t pose;
    float cov[3];
    lslam_estimate(g_f, &pose, cov);
    Matrix2d Pb;
    Pb << cov[0], cov[1], cov[1], cov[2];
    const Matrix2d Pe = o.P.topLeftCorner<2, 2>();
    const double lam = Eigen::SelfAdjointEigenSolver<Matrix2d>(Pb - Pe).eigenvalues().minCoeff();
    printf("  robot: min eigenvalue of P_bounded - P_exact %.3e (P_exact trace %.3e)\n", lam, Pe.trace());
    assert_true(lam > -0.02 * Pe.trace());
    const auto lms = landmarks_of(g_f);
    int worse = 0;
    for (const auto &kv : o.index) {
        const Lm &l = lms.at(kv.first);
        Matrix2d Lb;
        Lb << l.P[0], l.P[1], l.P[1], l.P[2];
        const Matrix2d Le = o.P.block<2, 2>(kv.second, kv.second);
        const double e = Eigen::SelfAdjointEigenSolver<Matrix2d>(Lb - Le).eigenvalues().minCoeff();
        worse += e < -0.02 * Le.trace();
    }
    assert_int_equal(worse, 0);
    // and it is not absurdly conservative: the robot position stays within 3 sigma of the oracle
    const double dx = pose.x_m - o.x(0), dy = pose.y_m - o.x(1);
    const Eigen::Vector2d e(dx, dy);
    assert_true(e.dot(Pb.inverse() * e) < 11.8);
}

// the comparison can fail: the oracle without the last scan differs by far more than the tolerance
void oracle_check_is_sensitive(void **)
{
    Drive d = make_drive(6);
    lslam_params_t p = params_for(d, LSLAM_FILTER_LSLAM_EXACT);
    const Oracle o = run_both(d, g_f, p);
    Drive d2 = d;
    for (auto it = d2.ev.rbegin(); it != d2.ev.rend(); ++it) {
        if (it->kind == 'O' && !it->obs.empty()) {
            it->obs.pop_back();  // drop one observation of the last scan
            break;
        }
    }
    lslam_filter_t *f2 = (lslam_filter_t *)std::calloc(1, sizeof(lslam_filter_t));
    run_both(d2, f2, p, false);
    lslam_pose_t a, b;
    lslam_estimate(g_f, &a, nullptr);
    lslam_estimate(f2, &b, nullptr);
    printf("  dropping one observation moves the robot by %.3e m\n", std::hypot(a.x_m - b.x_m, a.y_m - b.y_m));
    assert_true(std::hypot(a.x_m - b.x_m, a.y_m - b.y_m) > 2e-3);
    (void)o;
    std::free(f2);
}

}  // namespace

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(exact_variant_equals_full_kalman_filter),
        cmocka_unit_test(unbounded_lslam_equals_full_kalman_filter),
        cmocka_unit_test(bounded_lslam_is_conservative),
        cmocka_unit_test(oracle_check_is_sensitive),
    };
    return cmocka_run_group_tests_name("oracle", tests, setup, teardown);
}
