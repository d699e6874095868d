// The exact oracle (docs/algorithm.md, "Proving the filter"). Fix the orientation history:
// translation and landmarks are then a linear-Gaussian problem whose exact posterior is one full
// Kalman filter over [p, eta, theta_1 .. theta_n]. This test computes that filter with Eigen in
// double precision, with its own implementation of the model (eq. 1, eq. 18, the conditioning of
// the translation on the heading increment, the heading proposal's deviation eta), and compares
// after every scan - means, covariances, the dense filter's robot-landmark cross-covariances and
// the log weight (read before normalisation by wrapping lslam_pf_normalise at link time):
//  - the heading given (lslam_control_aided): lslam-exact, and lslam with enough slots and an
//    endless window (no freezing), through both scan paths (heading proposal on and off), with and
//    without conditioning, with slip: equal up to float rounding;
//  - the heading not given (the default heading-proposal path): eta is a Gaussian between scans,
//    updated with the scan, drawn, and the state conditioned on the draw; the oracle conditions on
//    the heading the core drew: equal, and the draws are N(0, 1) against the oracle's posterior;
//  - lslam with 3 slots and a 1-scan window (freezing + covariance intersection at re-entry):
//    conservative, its robot and landmark covariances are not below the exact ones;
//  - lslam-paper on a chain where its smoothing pass is exact;
//  - the comparison itself fails on a drive with one observation dropped.
// Tolerances: the core runs in float32 (24-bit mantissa). Positions reach 75 m (ulp 7.6e-6 m) and
// a run makes ~2000 sequential updates; the observed differences of the means stay below 1.4e-4 m,
// so the tolerance is 5e-4 m for means and 2 % (+1e-7 m^2) for covariances, below any modelling
// difference: dropping a single observation of the last scan is 37 times the tolerance.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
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

// the exact filter over x = [p (2), eta, theta_1 .. theta_n]: eta is the heading deviation of the
// heading-proposal path since the last scan (variance 0 when the heading is given)
struct Oracle {
    VectorXd x;
    MatrixXd P;
    std::map<uint32_t, int> index;  // landmark id -> state index
    double loglik = 0;              // log-likelihood of the scan's matches and new landmarks
    Oracle() : x(VectorXd::Zero(3)), P(MatrixXd::Zero(3, 3)) {}

    // translation over dt from heading phi with measured (v, s) and the given heading increment
    void predict(const Car &c, double phi, double dphi, double v, double s, double dt, double sv, double ss,
                 bool condition, double slip)
    {
        // conditioning linearised at lin = (dv, ds) from the measured control; the second pass
        // relinearises at the first pass's conditional mean (one Gauss-Newton step)
        const Eigen::Matrix2d Sig = Eigen::Vector2d(sv * sv, ss * ss).asDiagonal();
        Eigen::Vector2d lin = Eigen::Vector2d::Zero();
        Eigen::Vector2d m = Eigen::Vector2d::Zero();
        Eigen::Matrix2d C = Sig;
        double g[2], w, dg[3];
        for (int pass = 0; pass < (condition ? 2 : 1); pass++) {
            if (pass == 1) lin = m;
            rates(c, phi, s + lin(1), g, w, dg);
            const double vl = v + lin(0);
            const Eigen::Vector2d a(dt * w, dt * vl * dg[2]);
            if (condition) {
                const double r = dt * dt * dg[2] * dg[2] * sv * sv * ss * ss;
                const Eigen::Vector2d Sa = Sig * a;
                const double saa = a.dot(Sa) + r;
                const double eta = dphi - dt * vl * w + a.dot(lin);
                m = Sa / saa * eta;
                C = Sig - Sa * Sa.transpose() / saa;
            }
        }
        const double vl = v + lin(0);
        Eigen::Matrix2d B;
        B << dt * g[0], dt * vl * dg[0], dt * g[1], dt * vl * dg[1];
        x.head<2>() += dt * vl * Eigen::Vector2d(g[0], g[1]) + B * (m - lin);
        P.topLeftCorner<2, 2>() += B * C * B.transpose() + slip * dt * Matrix2d::Identity();
    }

    // the heading-proposal interval: p += dt v g(phi) + G eta + B d, eta += a^T d (G = dt v dg/dphi),
    // d ~ N(0, diag(sv^2, ss^2)); eta's mean stays 0 (the deviation from the nominal heading)
    void predict_eta(const Car &c, double phi, double v, double s, double dt, double sv, double ss)
    {
        double g[2], w, dg[3];
        rates(c, phi, s, g, w, dg);
        const double e = 1e-6;
        double gp[2], gm[2], wp, wm, dd[3];
        rates(c, phi + e, s, gp, wp, dd);
        rates(c, phi - e, s, gm, wm, dd);
        const int n = (int)x.size();
        VectorXd u = VectorXd::Zero(n);  // F = I + u e_2^T: the translation's sensitivity to eta
        u(0) = dt * v * (gp[0] - gm[0]) / (2 * e);
        u(1) = dt * v * (gp[1] - gm[1]) / (2 * e);
        MatrixXd N = MatrixXd::Zero(n, 2);
        N(0, 0) = dt * g[0];
        N(0, 1) = dt * v * dg[0];
        N(1, 0) = dt * g[1];
        N(1, 1) = dt * v * dg[1];
        N(2, 0) = dt * w;
        N(2, 1) = dt * v * dg[2];
        const Matrix2d Sig = Eigen::Vector2d(sv * sv, ss * ss).asDiagonal();
        // x = F x, P = F P F^T + N Sig N^T; F differs from I in one column, so
        // F P F^T = P + u P_2. + P_.2 u^T + P_22 u u^T (O(n^2), not a product of n x n matrices)
        const Eigen::RowVectorXd r2 = P.row(2);
        const VectorXd c2 = P.col(2);
        x += u * x(2);
        x.head<2>() += dt * v * Eigen::Vector2d(g[0], g[1]);
        P += u * r2 + c2 * u.transpose() + P(2, 2) * u * u.transpose() + N * Sig * N.transpose();
    }

    static void measurement(double d, double b, double phi, double sd, double sb, Vector2d &z, Matrix2d &R)
    {
        const double al = phi + b;
        z << d * std::cos(al), d * std::sin(al);
        Eigen::Matrix2d J;
        J << std::cos(al), -d * std::sin(al), std::sin(al), d * std::cos(al);
        R = J * Eigen::Vector2d(sd * sd, sb * sb).asDiagonal() * J.transpose();
    }

    void add(uint32_t id, const Vector2d &z, const Matrix2d &R, double new_chi2)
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
        loglik += -0.5 * new_chi2 - std::log(2 * M_PI) - 0.5 * std::log(R.determinant());
    }

    // z = theta_i - p - J eta + noise, J = (-z_y, z_x) (zero effect when eta has no variance)
    void update(int i, const Vector2d &z, const Matrix2d &R)
    {
        const int n = (int)x.size();
        MatrixXd H = MatrixXd::Zero(2, n);
        H.leftCols(2) = -Matrix2d::Identity();
        H(0, 2) = z(1);
        H(1, 2) = -z(0);
        H.block<2, 2>(0, i) = Matrix2d::Identity();
        const Vector2d y = z - H * x;
        const MatrixXd PHt = P * H.transpose();
        const Matrix2d S = H * PHt + R;
        const MatrixXd K = PHt * S.inverse();
        x += K * y;
        // Joseph form (I - K H) P (I - K H)^T + K R K^T, expanded into products of n x 2 and
        // 2 x n factors (no symmetry of P assumed): P - K (H P) - (P H^T) K^T + K (H P H^T + R) K^T
        const MatrixXd HP = H * P;
        P += K * S * K.transpose() - K * HP - PHt * K.transpose();
        loglik += -0.5 * y.dot(S.inverse() * y) - std::log(2 * M_PI) - 0.5 * std::log(S.determinant());
    }

    // condition on eta = value, then eta is spent (mean and variance 0 for the next interval)
    void condition_eta(double value)
    {
        const double var = P(2, 2);
        if (var > 0) {
            const VectorXd c = P.col(2);
            x += c * ((value - x(2)) / var);
            P -= c * c.transpose() / var;
        }
        x(2) = 0;
        P.row(2).setZero();
        P.col(2).setZero();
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
    Car vehicle{2.83, 0.76, 3.78, 0.5};
    double sv = 0.7, ss = 0.0174533, sd = 0.1, sb = 0.0174533;
};

// one control sample of a drive: the measured (noisy) control logged, the truth moved with the
// true one over dt at speed V and steering s
void drive_step(Drive &d, lslam_rng_t &rng, int64_t &t, double &x, double &y, double &phi, double V, double s, double dt)
{
    const float vn = (float)(V + d.sv * lslam_rng_normal(&rng));
    const float sn = (float)(s + d.ss * lslam_rng_normal(&rng));
    d.ev.push_back({t, 'C', vn, sn, phi, {}});
    double g[2], w, dg[3];
    rates(d.vehicle, phi, s, g, w, dg);
    x += dt * V * g[0];
    y += dt * V * g[1];
    phi = wrap(phi + dt * V * w);
    t += 25000;
}

// two rows of landmarks along the oval's straights, `spacing` apart (6 m: up to 10 in view; 2 m:
// up to 30)
Drive make_drive(uint64_t seed, double spacing = 6.0)
{
    Drive d;
    std::vector<Vector2d> lm;
    const int per_row = (int)(66.0 / spacing) + 1;
    for (int i = 0; i < per_row; i++) {
        lm.emplace_back(-5.0 + spacing * i, -6.0 + 0.7 * (i % 3));
        lm.emplace_back(-5.0 + spacing * i, 26.0 - 0.5 * (i % 2));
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
                                  : std::atan(d.vehicle.L / 10.0);
        drive_step(d, rng, t, x, y, phi, V, s_true, dt);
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
    p.vehicle = {(float)d.vehicle.L, (float)d.vehicle.H, (float)d.vehicle.a, (float)d.vehicle.b, LSLAM_MOTION_CAR};
    p.sigma_v_mps = (float)d.sv;
    p.sigma_steer_rad = (float)d.ss;
    p.sigma_range_m = (float)d.sd;
    p.sigma_bearing_rad = (float)d.sb;
    p.known_association = 1;
    p.condition_translation = 1;
    return p;
}

// the log weight of the scan, read before normalisation by wrapping lslam_pf_normalise at link time
float g_logw0;

struct Lm {
    float m[2], P[3];
    int slot;
};

std::map<uint32_t, Lm> landmarks_of(const lslam_filter_t *f)
{
    std::map<uint32_t, Lm> out;
    for (uint16_t i = 0; i < lslam_landmark_count(f, 0); i++) {
        lslam_landmark_est_t e;
        lslam_landmark_get(f, 0, i, &e);
        const uint16_t slot = f->particle[0].lm[i].slot;
        out[e.id] = {{e.m[0], e.m[1]}, {e.P[0], e.P[1], e.P[2]}, slot == LSLAM_NONE ? -1 : (int)slot};
    }
    return out;
}

// Tolerances: the core runs in float32 (24-bit mantissa). Means 5e-4 m; covariances 2 % of the
// scale (+1e-7 m^2), cross-covariances 2 % of sqrt(P_ii P_jj). Returns the largest difference in
// units of its tolerance (below 1: equal); `cross`: also the robot-landmark cross-covariances of
// the dense filter's active landmarks
// particle 0's heading now (between scans the filter holds the odometry pre-integrated; the
// accessor applies it)
static double heading_now(const lslam_filter_t *f)
{
    lslam_pose_t q;
    assert_int_equal(lslam_particle_pose(f, 0, &q), LSLAM_OK);
    return (double)q.phi_rad;
}

struct Diff {
    double ratio = 0, mean_m = 0;
    void take(double diff, double tol) { ratio = std::fmax(ratio, std::fabs(diff) / tol); }
};

Diff discrepancy(const lslam_filter_t *f, const Oracle &o, bool cross)
{
    Diff d;
    lslam_pose_t pose;
    float cov[3];
    assert_int_equal(lslam_estimate(f, &pose, cov), LSLAM_OK);
    d.take(pose.x_m - o.x(0), 5e-4);
    d.take(pose.y_m - o.x(1), 5e-4);
    d.mean_m = std::hypot(pose.x_m - o.x(0), pose.y_m - o.x(1));
    const double rs = std::sqrt(o.P(0, 0) * o.P(1, 1));
    d.take(cov[0] - o.P(0, 0), 0.02 * o.P(0, 0) + 1e-7);
    d.take(cov[1] - o.P(0, 1), 0.02 * rs + 1e-7);
    d.take(cov[2] - o.P(1, 1), 0.02 * o.P(1, 1) + 1e-7);
    const auto lms = landmarks_of(f);
    if (lms.size() != o.index.size()) {
        d.ratio = INFINITY;
        return d;
    }
    const uint16_t st = f->dense_stride;
    const float *P = f->particle[0].P;
    for (const auto &kv : o.index) {
        const auto it = lms.find(kv.first);
        if (it == lms.end()) {
            d.ratio = INFINITY;
            return d;
        }
        const int i = kv.second;
        const Lm &l = it->second;
        d.take(l.m[0] - o.x(i), 5e-4);
        d.take(l.m[1] - o.x(i + 1), 5e-4);
        d.mean_m = std::fmax(d.mean_m, std::hypot(l.m[0] - o.x(i), l.m[1] - o.x(i + 1)));
        const double ls = std::sqrt(o.P(i, i) * o.P(i + 1, i + 1));
        d.take(l.P[0] - o.P(i, i), 0.02 * o.P(i, i) + 1e-7);
        d.take(l.P[1] - o.P(i, i + 1), 0.02 * ls + 1e-7);
        d.take(l.P[2] - o.P(i + 1, i + 1), 0.02 * o.P(i + 1, i + 1) + 1e-7);
        if (cross && l.slot >= 0) {
            const int a = 2 + 2 * l.slot;
            for (int r = 0; r < 2; r++)
                for (int c = 0; c < 2; c++) {
                    const double tol = 0.02 * std::sqrt(o.P(i + r, i + r) * o.P(c, c)) + 1e-7;
                    // the packed upper triangle (src/densekf.h): (c, a + r), c < a
                    d.take(P[(size_t)c * st - (size_t)c * (c + 1) / 2 + a + r] - o.P(i + r, c), tol);
                }
        }
    }
    return d;
}

// Run the core and the oracle side by side over a drive and compare after every scan.
//  aided: the true heading is given (lslam_control_aided); else the heading-proposal path runs and
//  the oracle conditions on the heading the core drew (its deviation from the nominal heading is
//  read back), collecting the draw's z-score against the oracle's posterior of eta.
struct Run {
    bool aided = true;
    bool oracle = true;
    bool cross = true;
    bool weights = true;
    double slip = 0;
    // out
    Diff worst;
    double worst_ll = 0;  // largest weight difference in units of its tolerance
    std::vector<double> eta_z;
    int scans = 0;
};

Oracle run_both(const Drive &d, lslam_filter_t *f, const lslam_params_t &p, Run &run,
                const std::function<void(const lslam_filter_t *, const Oracle &)> &per_scan = nullptr)
{
    const lslam_pose_t start = {0, 0, 0};
    assert_int_equal(lslam_init(f, &p, &start, 1), LSLAM_OK);
    Oracle o;
    double phi_prev = 0.0, v = 0, s = 0;
    int64_t t_prev = 0;
    bool have = false;
    for (const auto &e : d.ev) {
        const double dt = (double)(float)((e.t - t_prev) * 1e-6f);
        if (have && e.t > t_prev && run.oracle) {
            if (run.aided) {
                // the filter works in float: give the oracle the same heading increment it sees
                const double dphi = wrap((double)(float)e.phi - (double)(float)phi_prev);
                o.predict(d.vehicle, (double)(float)phi_prev, dphi, v, s, dt, d.sv, d.ss, p.condition_translation != 0,
                          run.slip);
            } else {
                o.predict_eta(d.vehicle, heading_now(f), v, s, dt, d.sv, d.ss);
            }
        }
        if (e.kind == 'C') {
            const lslam_status_t st = run.aided ? lslam_control_aided(f, e.t, e.v, e.s, (float)e.phi)
                                                : lslam_control(f, e.t, e.v, e.s);
            assert_int_equal(st, LSLAM_OK);
            v = e.v;
            s = e.s;
            have = true;
        } else {
            // the held control again at the scan time: the motion up to it is done here, so the
            // nominal heading of the scan can be read before the scan
            const lslam_status_t st = run.aided ? lslam_control_aided(f, e.t, (float)v, (float)s, (float)e.phi)
                                                : lslam_control(f, e.t, (float)v, (float)s);
            assert_int_equal(st, LSLAM_OK);
            const double phi_nom = run.aided ? (double)(float)e.phi : heading_now(f);
            assert_int_equal(lslam_observe(f, e.t, e.obs.data(), (uint16_t)e.obs.size(), nullptr), LSLAM_OK);
            if (!run.oracle) {
                phi_prev = e.phi;
                t_prev = e.t;
                continue;
            }
            o.loglik = 0;
            for (const auto &ob : e.obs) {  // updates at the nominal heading
                if (o.index.count(ob.id) == 0) continue;
                Vector2d z;
                Matrix2d R;
                Oracle::measurement(ob.range_m, ob.bearing_rad, phi_nom, d.sd, d.sb, z, R);
                o.update(o.index[ob.id], z, R);
            }
            double phi_new = phi_nom;
            if (!run.aided && !e.obs.empty()) {
                phi_new = (double)f->particle[0].pose[2];
                const double eta = wrap(phi_new - phi_nom);
                if (o.P(2, 2) > 0) run.eta_z.push_back((eta - o.x(2)) / std::sqrt(o.P(2, 2)));
                o.condition_eta(eta);
            }
            for (const auto &ob : e.obs) {  // new landmarks at the drawn heading
                if (o.index.count(ob.id) != 0) continue;
                Vector2d z;
                Matrix2d R;
                Oracle::measurement(ob.range_m, ob.bearing_rad, phi_new, d.sd, d.sb, z, R);
                o.add(ob.id, z, R, p.new_chi2);
            }
            run.scans++;
            const Diff df = discrepancy(f, o, run.cross);
            if (df.ratio > run.worst.ratio) run.worst = df;
            if (run.weights && !e.obs.empty()) {
                run.worst_ll = std::fmax(run.worst_ll, std::fabs(g_logw0 - o.loglik) / (1e-3 * (std::fabs(o.loglik) + 10)));
            }
            if (per_scan) per_scan(f, o);
            if (getenv("ORACLE_TRACE")) {
                printf("trace t=%.1f n=%zu ratio=%.3f ll core %.4f oracle %.4f\n", e.t * 1e-6, e.obs.size(), df.ratio,
                       g_logw0, o.loglik);
            }
        }
        phi_prev = e.phi;
        t_prev = e.t;
    }
    return o;
}

void expect_equal(const char *what, const Run &run)
{
    printf("  %s: %d scans; worst difference %.2f of its tolerance (means %.2e m), weights %.2f\n", what, run.scans,
           run.worst.ratio, run.worst.mean_m, run.worst_ll);
    assert_true(run.worst.ratio < 1.0);
    if (run.weights) assert_true(run.worst_ll < 1.0);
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

// lslam-exact, given the heading: equal to the oracle after every scan (means, covariances,
// robot-landmark cross-covariances, weights), with and without conditioning the translation on
// the heading increment, with the heading proposal's scan path and the plain one, and with slip
void exact_variant_equals_full_kalman_filter(void **)
{
    for (uint64_t seed = 1; seed <= 3; seed++) {
        const Drive d = make_drive(seed);
        for (int cond = 0; cond < 2; cond++) {
            for (int hp = 0; hp < 2; hp++) {
                lslam_params_t p = params_for(d, LSLAM_FILTER_LSLAM_EXACT);
                p.condition_translation = (uint8_t)cond;
                p.heading_proposal = (uint8_t)hp;
                Run run;
                if (seed == 1 && cond == 1) {
                    run.slip = 0.02;
                    p.slip_m2ps = 0.02f;
                }
                run_both(d, g_f, p, run);
                char what[96];
                snprintf(what, sizeof what, "seed %d, conditioned %d, proposal path %d, slip %.2f", (int)seed, cond, hp,
                         run.slip);
                expect_equal(what, run);
            }
        }
    }
}

void unbounded_lslam_equals_full_kalman_filter(void **)
{
    const Drive d = make_drive(4);
    lslam_params_t p = params_for(d, LSLAM_FILTER_LSLAM);
    p.active_slots = 40;
    p.active_window = 60000;
    Run run;
    run_both(d, g_f, p, run);
    assert_int_equal(g_f->cnt.frozen, 0);
    expect_equal("lslam, unbounded", run);
}

// the heading-proposal path (the default; heading not given): between scans the heading
// deviation eta is a Gaussian jointly with the state, at a scan the matched observations update
// [x, eta] with H = [-I .. I .. -J], eta is drawn from its posterior and the state conditioned on
// it. The oracle does the same in double, conditioning on the heading the core drew: equal after
// every scan, weights included (p(z | past) with eta marginalised); and the draws are N(0, 1)
// against the oracle's posterior of eta (mean within 4 / sqrt(n), variance in [0.85, 1.15],
// 4.5 sigma of the sampling error for the 2796 draws). The third drive (landmarks 2 m apart, up
// to 30 in view) takes the augmented order on its crowded scans, the others draw eta first.
void heading_proposal_equals_kalman_filter(void **)
{
    std::vector<double> z;
    uint32_t first = 0, draws = 0;
    for (uint64_t seed = 1; seed <= 3; seed++) {
        const Drive d = make_drive(seed, seed == 3 ? 2.0 : 6.0);
        for (int kind = 0; kind < 2; kind++) {
            lslam_params_t p = params_for(d, kind == 0 ? LSLAM_FILTER_LSLAM_EXACT : LSLAM_FILTER_LSLAM);
            if (kind == 1) {
                p.active_slots = LSLAM_MAX_ACTIVE; // room for every landmark: no freezing
                p.active_window = 60000;
            }
            p.heading_proposal = 1;
            Run run;
            run.aided = false;
            run_both(d, g_f, p, run);
            char what[64];
            snprintf(what, sizeof what, "%s, seed %d, proposal", lslam_filter_name(p.kind), (int)seed);
            expect_equal(what, run);
            z.insert(z.end(), run.eta_z.begin(), run.eta_z.end());
            first += g_f->cnt.eta_first;
            draws += (uint32_t)run.eta_z.size();
        }
    }
    // both exact orders of the draw (densekf.h) were taken and checked: eta drawn first from the
    // stacked innovation of a few observations, the augmented state for many (the 2 m drive)
    printf("  %u of %u heading draws before the update\n", first, draws);
    assert_true(first > 100u && first + 100u < draws);
    double m = 0, v = 0;
    for (double e : z) m += e / (double)z.size();
    for (double e : z) v += (e - m) * (e - m) / (double)(z.size() - 1);
    printf("  %zu heading draws: z-score mean %.3f, variance %.3f\n", z.size(), m, v);
    assert_true(z.size() > 1000);
    assert_true(std::fabs(m) < 4.0 / std::sqrt((double)z.size()));
    assert_true(v > 0.85 && v < 1.15);
}

// P_bounded - P_exact is positive semi-definite (within 2 % of the trace) on the robot block and on
// every landmark's marginal at every scan
struct Conservative {
    int worse = 0, checks = 0;
    double worst_nis = 0;
    void operator()(const lslam_filter_t *f, const Oracle &o)
    {
        lslam_pose_t pose;
        float cov[3];
        lslam_estimate(f, &pose, cov);
        Matrix2d Pb;
        Pb << cov[0], cov[1], cov[1], cov[2];
        const Matrix2d Pe = o.P.topLeftCorner<2, 2>();
        const double lam = Eigen::SelfAdjointEigenSolver<Matrix2d>(Pb - Pe).eigenvalues().minCoeff();
        worse += lam < -0.02 * Pe.trace();
        checks++;
        const auto lms = landmarks_of(f);
        for (const auto &kv : o.index) {
            const Lm &l = lms.at(kv.first);
            Matrix2d Lb;
            Lb << l.P[0], l.P[1], l.P[1], l.P[2];
            const Matrix2d Le = o.P.block<2, 2>(kv.second, kv.second);
            const double e = Eigen::SelfAdjointEigenSolver<Matrix2d>(Lb - Le).eigenvalues().minCoeff();
            worse += e < -0.02 * Le.trace();
            checks++;
        }
        // not absurdly conservative: the robot stays within 3 sigma of the oracle
        const Eigen::Vector2d dx(pose.x_m - o.x(0), pose.y_m - o.x(1));
        worst_nis = std::fmax(worst_nis, dx.dot(Pb.inverse() * dx));
    }
};

// lslam with 3 slots and a 1-scan window on drive 5, the heading given or not, checked after
// every scan by c
void bounded_run(bool aided, Run &run, Conservative &c)
{
    const Drive d = make_drive(5);
    lslam_params_t p = params_for(d, LSLAM_FILTER_LSLAM);
    p.active_slots = 3;
    p.active_window = 1;
    p.heading_proposal = 1;
    run.aided = aided;
    run.cross = false;
    run.weights = false;
    run_both(d, g_f, p, run, std::ref(c));
    printf("  %d of %d covariance checks below the exact ones; worst robot NIS %.2f\n", c.worse, c.checks, c.worst_nis);
}

void bounded_lslam_is_conservative(void **)
{
    Run run;
    Conservative c;
    bounded_run(true, run, c);
    assert_true(g_f->cnt.frozen > 50);
    assert_true(g_f->cnt.reentered > 50);
    assert_int_equal(c.worse, 0);
    assert_true(c.worst_nis < 11.8);
}

// the same with the heading-proposal path: the re-entry inflates the heading deviation's
// covariance with the active side; the oracle conditions on the heading the bounded core drew.
// The covariances stay conservative; the means do not stay within 3 sigma of the exact ones (robot
// NIS median 4.9, max 43 on this drive, against 5.6 max given the heading): the state is
// conditioned on a heading drawn from the wider bounded posterior, and conditioning a
// conservative joint bound on a value is not conservative for the conditional
// (docs/algorithm.md). The filter's consistency against the truth is test_nees's subject.
void bounded_heading_proposal_is_conservative(void **)
{
    Run run;
    Conservative c;
    bounded_run(false, run, c);
    assert_true(g_f->cnt.reentered > 50);
    assert_int_equal(c.worse, 0);
    // the heading deviation's bounded posterior is not narrower than the exact one: the draws'
    // z-scores against the exact posterior have a variance of at least 1 (less 4 sigma of the
    // sampling error, 0.26 for ~470 draws)
    double v = 0;
    for (double z : run.eta_z) v += z * z / (double)run.eta_z.size();
    printf("  %zu heading draws: z-score variance against the exact posterior %.3f\n", run.eta_z.size(), v);
    assert_true(run.eta_z.size() > 400);
    assert_true(v > 0.74);
}

// lslam-paper's smoothing pass (eqs. 25-30) where it is exact: a chain in which the robot starts
// known, landmark C is mapped at the start, B is mapped after 1 s and C is seen again after 2 s.
// The track's correction at the third scan goes back to the second through the RTS gain and moves
// B (last updated there) by P_B,p P_pp^-1 dp; the future observation of C depends on the past only
// through the robot, so this equals the exact posterior. Without the pass B stays put.
void paper_smoothing_is_exact_on_a_chain(void **)
{
    Drive d;
    const double lmC[2] = {10.0, 4.0}, lmB[2] = {14.0, -5.0};
    double x = 0, y = 0, phi = 0;
    const double dt = 0.025, V = 3.0, S = 0.05;
    int64_t t = 0;
    lslam_rng_t rng;
    lslam_rng_seed(&rng, 11);
    auto scan = [&](const double *lm, uint32_t id) {
        const double dx = lm[0] - x, dy = lm[1] - y;
        Drive::Ev o{t, 'O', 0, 0, phi, {}};
        o.obs.push_back({(float)(std::hypot(dx, dy) + d.sd * lslam_rng_normal(&rng)),
                         (float)wrap(std::atan2(dy, dx) - phi + d.sb * lslam_rng_normal(&rng)), id});
        d.ev.push_back(o);
    };
    for (int k = 0; k <= 80; k++) {
        if (k == 0) scan(lmC, 1);
        if (k == 40) scan(lmB, 2);
        if (k == 80) {
            scan(lmC, 1);
            break;
        }
        drive_step(d, rng, t, x, y, phi, V, S, dt);
    }
    lslam_params_t p = params_for(d, LSLAM_FILTER_LSLAM_PAPER);
    float b_before[2] = {0, 0};
    int scan_no = 0;
    Run run;
    run.cross = false;
    run.weights = false;
    run_both(d, g_f, p, run, [&](const lslam_filter_t *f, const Oracle &) {
        if (++scan_no == 2) {
            lslam_landmark_est_t e;
            lslam_landmark_get(f, 0, 1, &e);
            b_before[0] = e.m[0];
            b_before[1] = e.m[1];
        }
    });
    lslam_landmark_est_t e;
    assert_int_equal(lslam_landmark_get(g_f, 0, 1, &e), LSLAM_OK);
    const double moved = std::hypot(e.m[0] - b_before[0], e.m[1] - b_before[1]);
    printf("  the third scan moved B by %.3f m\n", moved);
    assert_true(moved > 0.02);  // 40 times the tolerance: the pass did something
    expect_equal("lslam-paper, chain", run);
}

// the comparison can fail: the core run on the drive with one observation of the last scan
// dropped differs from the oracle of the whole drive by far more than the tolerance
void oracle_check_is_sensitive(void **)
{
    Drive d = make_drive(6);
    lslam_params_t p = params_for(d, LSLAM_FILTER_LSLAM_EXACT);
    Run whole;
    const Oracle o = run_both(d, g_f, p, whole);
    expect_equal("whole drive", whole);
    Drive d2 = d;
    for (auto it = d2.ev.rbegin(); it != d2.ev.rend(); ++it) {
        if (it->kind == 'O' && it->obs.size() > 1) {
            it->obs.erase(it->obs.begin());  // drop one observation of a known landmark
            break;
        }
    }
    Run core_only;
    core_only.oracle = false;
    run_both(d2, g_f, p, core_only);
    const Diff df = discrepancy(g_f, o, true);
    printf("  one observation dropped: %.1f times the tolerance (means %.2e m)\n", df.ratio, df.mean_m);
    assert_true(df.ratio > 4.0);
}

}  // namespace

extern "C" float __real_lslam_pf_normalise(lslam_pf_t *pf, int *all_faulted);
extern "C" float __wrap_lslam_pf_normalise(lslam_pf_t *pf, int *all_faulted)
{
    g_logw0 = pf->logw[0];
    return __real_lslam_pf_normalise(pf, all_faulted);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(exact_variant_equals_full_kalman_filter),
        cmocka_unit_test(unbounded_lslam_equals_full_kalman_filter),
        cmocka_unit_test(heading_proposal_equals_kalman_filter),
        cmocka_unit_test(bounded_lslam_is_conservative),
        cmocka_unit_test(bounded_heading_proposal_is_conservative),
        cmocka_unit_test(paper_smoothing_is_exact_on_a_chain),
        cmocka_unit_test(oracle_check_is_sensitive),
    };
    return cmocka_run_group_tests_name("oracle", tests, setup, teardown);
}
