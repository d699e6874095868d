// The exact oracle of the 6-DoF L-SLAM (docs/algorithm.md section 10): with the rotation history
// fixed (lslam3_control_aided gives the true rotation), position and landmarks are a linear-
// Gaussian problem whose exact posterior is one full Kalman filter over [p, theta_1 .. theta_n].
// This test computes it with Eigen in double precision, with its own implementation of every
// model - the airplane's and the rigid body's translation with the rotation at the interval's
// midpoint (the start's turned by the measured rates over half the interval), the velocity noise
// and the midpoint rotation's error turning the velocity, rotated into the world, the spherical measurement of eq. 5 and
// its first-order covariance rotated by R (eq. 39), the new landmark theta = p + z - and compares
// after every scan the position, every landmark's mean, the whole covariance (robot-landmark and
// landmark-landmark blocks included) and the log weight (read before normalisation by wrapping
// lslam_pf_normalise at link time). Then the comparison is shown able to fail: the core run on the
// drive with one observation dropped differs from the oracle of the whole drive by many times the
// tolerance.
// The drive: a 3-D path (rolls, pitches, climbs) through landmarks in a 4 m ball around it (at
// least 1.5 m apart), a
// laser of 4 m with a 120 deg field of view both ways (the paper's set-up), 0.1 s controls, a scan
// every second control, 200 controls. Tolerances: float32 core, positions below 20 m, a few
// hundred sequential 3-D updates: means within 2e-4 m, covariances within 1 % + 1e-8 m^2,
// log weight within 2e-3.
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <Eigen/Dense>

extern "C" {
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "lslam/filter3.h"
#include "lslam/particles.h"
}

using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

static float g_logw0;
static int g_wrap_calls;

namespace {

Matrix3d rot_axis(int axis, double a)
{
    return Eigen::AngleAxisd(a, Vector3d::Unit(axis)).toRotationMatrix();
}

Matrix3d expm(const Vector3d &w)
{
    const double t = w.norm();
    if (t < 1e-12) return Matrix3d::Identity();
    return Eigen::AngleAxisd(t, w / t).toRotationMatrix();
}

struct Step {
    double u[6];  // the measured control held from this step on
    Matrix3d R;   // the true rotation at this time (given to the filter)
    bool scan;
    std::vector<lslam3_obs_t> obs;
};

struct Drive {
    int motion;
    double dt;
    std::vector<Step> steps;
};

// the test's own spherical measurement: body point z and its first-order covariance
void sph(double d, double az, double el, double sd, double sa, double se, Vector3d &z, Matrix3d &Q)
{
    const double ca = std::cos(az), sa_ = std::sin(az), ce = std::cos(el), s_e = std::sin(el);
    z << d * ce * ca, d * ce * sa_, d * s_e;
    Matrix3d J;
    J << ce * ca, -d * ce * sa_, -d * s_e * ca, ce * sa_, d * ce * ca, -d * s_e * sa_, s_e, 0.0, d * ce;
    const Eigen::DiagonalMatrix<double, 3> D(sd * sd, sa * sa, se * se);
    Q = J * D * J.transpose();
}

Drive make_drive(int motion, const lslam3_params_t &prm, unsigned seed)
{
    std::srand(seed);
    auto gauss = []() {
        double u1 = (std::rand() + 1.0) / (RAND_MAX + 2.0), u2 = (std::rand() + 1.0) / (RAND_MAX + 2.0);
        return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
    };
    auto uni = []() { return std::rand() / (double)RAND_MAX; };
    Drive d;
    d.motion = motion;
    d.dt = 0.1;
    // the true path, and landmarks in a 4 m ball around it
    Vector3d p(0, 0, 0);
    Matrix3d R = Matrix3d::Identity();
    std::vector<Vector3d> path;
    std::vector<Matrix3d> rots;
    std::vector<std::array<double, 6>> utrue;
    const int n = 200;
    for (int k = 0; k < n; k++) {
        const double t = k * d.dt;
        std::array<double, 6> u{};
        if (motion == LSLAM3_MOTION_AIRPLANE) {
            u = {0.5, 0.25 * std::sin(0.3 * t), 0.12 + 0.05 * std::cos(0.21 * t), 0, 0, 0};
        } else {
            u = {0.5, 0.1 * std::sin(0.2 * t), 0.05, 0.15 * std::sin(0.25 * t), 0.08, 0.2 * std::cos(0.15 * t)};
        }
        path.push_back(p);
        rots.push_back(R);
        utrue.push_back(u);
        if (motion == LSLAM3_MOTION_AIRPLANE) { // translated at the midpoint's rotation
            p += u[0] * d.dt * (R * rot_axis(1, u[2] * d.dt / 2) * rot_axis(0, u[1] * d.dt / 2)).col(0);
            R = R * rot_axis(1, u[2] * d.dt) * rot_axis(0, u[1] * d.dt);
        } else {
            p += d.dt * R * expm(d.dt / 2 * Vector3d(u[3], u[4], u[5])) * Vector3d(u[0], u[1], u[2]);
            R = R * expm(d.dt * Vector3d(u[3], u[4], u[5]));
        }
    }
    std::vector<Vector3d> lm;
    for (int k = 0; k < n; k += 8) {
        for (int j = 0; j < 5; j++) {
            Vector3d o(2 * uni() - 1, 2 * uni() - 1, 2 * uni() - 1);
            if (o.norm() > 1.0 || o.norm() < 0.2) continue;
            const Vector3d q = path[k] + 4.0 * o;
            bool apart = true; // unambiguous: at least 1.5 m from every other landmark
            for (const auto &l : lm) apart = apart && (l - q).norm() >= 1.5;
            if (apart) lm.push_back(q);
        }
    }
    const double sv[3] = {prm.sigma_v_mps[0], prm.sigma_v_mps[1], prm.sigma_v_mps[2]};
    for (int k = 0; k < n; k++) {
        Step s;
        const auto &u = utrue[k];
        for (int i = 0; i < 6; i++) s.u[i] = u[i];
        // the measured velocity carries the noise the filter's translation model assumes
        if (motion == LSLAM3_MOTION_AIRPLANE) {
            s.u[0] += sv[0] * gauss();
        } else {
            for (int i = 0; i < 3; i++) s.u[i] += sv[i] * gauss();
        }
        s.R = rots[k];
        s.scan = k > 0 && k % 2 == 0;
        if (s.scan) {
            for (size_t j = 0; j < lm.size() && s.obs.size() < LSLAM3_MAX_OBS; j++) {
                const Vector3d q = rots[k].transpose() * (lm[j] - path[k]);
                const double r = q.norm(), az = std::atan2(q.y(), q.x()), el = std::atan2(q.z(), q.head<2>().norm());
                if (r > 4.0 || std::fabs(az) > M_PI / 3 || std::fabs(el) > M_PI / 3) continue;
                lslam3_obs_t o;
                o.range_m = (float)(r + prm.sigma_range_m * gauss());
                o.az_rad = (float)(az + prm.sigma_az_rad * gauss());
                o.el_rad = (float)(el + prm.sigma_el_rad * gauss());
                o.id = (uint32_t)j;
                s.obs.push_back(o);
            }
        }
        d.steps.push_back(s);
    }
    // the true translation of step k used the measured velocity's true value; the filter sees the
    // noisy one - exactly the model's assumption
    return d;
}

struct Oracle {
    VectorXd x;
    MatrixXd P;
    std::vector<uint32_t> ids;
    double logw = 0.0;
};

// the oracle's prediction over dt with control u from the rotation R of the interval's start
void predict(Oracle &o, const Drive &d, const lslam3_params_t &prm, const double *u, const Matrix3d &R0, double dt)
{
    Matrix3d R;
    if (d.motion == LSLAM3_MOTION_AIRPLANE) {
        R = R0 * rot_axis(1, u[2] * dt / 2) * rot_axis(0, u[1] * dt / 2);
    } else {
        R = R0 * expm(dt / 2 * Vector3d(u[3], u[4], u[5]));
    }
    Matrix3d Sv = Matrix3d::Zero();
    Vector3d v;
    if (d.motion == LSLAM3_MOTION_AIRPLANE) {
        v << u[0], 0, 0;
        Sv(0, 0) = (double)prm.sigma_v_mps[0] * prm.sigma_v_mps[0];
    } else {
        v << u[0], u[1], u[2];
        for (int i = 0; i < 3; i++) Sv(i, i) = (double)prm.sigma_v_mps[i] * prm.sigma_v_mps[i];
    }
    // and the midpoint rotation's error, the rate noise over dt / 2, turning the velocity
    Matrix3d A = Matrix3d::Zero();
    for (int i = 0; i < 3; i++) A(i, i) = dt * dt / 4 * prm.sigma_w_rps[i] * prm.sigma_w_rps[i];
    if (d.motion == LSLAM3_MOTION_AIRPLANE) A(2, 2) = 0; // no yaw rate
    Matrix3d vx;
    vx << 0, -v(2), v(1), v(2), 0, -v(0), -v(1), v(0), 0;
    Sv += vx * A * vx.transpose();
    o.x.head<3>() += dt * R * v;
    o.P.topLeftCorner<3, 3>() += dt * dt * R * Sv * R.transpose();
}

void observe(Oracle &o, const lslam3_params_t &prm, const Matrix3d &R, const std::vector<lslam3_obs_t> &obs)
{
    for (const auto &ob : obs) {
        Vector3d zb;
        Matrix3d Qb;
        sph(ob.range_m, ob.az_rad, ob.el_rad, prm.sigma_range_m, prm.sigma_az_rad, prm.sigma_el_rad, zb, Qb);
        const Vector3d z = R * zb;
        const Matrix3d Q = R * Qb * R.transpose();
        size_t j = 0;
        while (j < o.ids.size() && o.ids[j] != ob.id) j++;
        const long n = o.x.size();
        if (j == o.ids.size()) {
            VectorXd x2(n + 3);
            x2 << o.x, o.x.head<3>() + z;
            MatrixXd P2 = MatrixXd::Zero(n + 3, n + 3);
            P2.topLeftCorner(n, n) = o.P;
            P2.block(n, 0, 3, n) = o.P.topRows(3);
            P2.block(0, n, n, 3) = o.P.leftCols(3);
            P2.block<3, 3>(n, n) = o.P.topLeftCorner<3, 3>() + Q;
            o.x = x2;
            o.P = P2;
            o.ids.push_back(ob.id);
            // p0: the 3-D density at new_chi2 with the measurement's covariance
            o.logw += -0.5 * prm.new_chi2 - 1.5 * std::log(2 * M_PI) - 0.5 * std::log(Q.determinant());
            continue;
        }
        const long a = 3 + 3 * (long)j;
        MatrixXd H = MatrixXd::Zero(3, n);
        H.block<3, 3>(0, 0) = -Matrix3d::Identity();
        H.block<3, 3>(0, a) = Matrix3d::Identity();
        const Vector3d y = z - H * o.x;
        const Matrix3d S = H * o.P * H.transpose() + Q;
        const MatrixXd K = o.P * H.transpose() * S.inverse();
        o.x += K * y;
        o.P = (MatrixXd::Identity(n, n) - K * H) * o.P;
        o.P = 0.5 * (o.P + o.P.transpose()).eval();
        o.logw += -0.5 * y.dot(S.inverse() * y) - 1.5 * std::log(2 * M_PI) - 0.5 * std::log(S.determinant());
    }
}

// the worst deviation of the core from the oracle, in units of the tolerances
double compare(const lslam3_filter_t *f, const Oracle &o, bool check_ids)
{
    double worst = 0.0;
    float p[3], Pp[6];
    lslam3_particle_pose(f, 0, p, Pp, nullptr);
    for (int c = 0; c < 3; c++) worst = std::fmax(worst, std::fabs(p[c] - o.x(c)) / 2e-4);
    const uint16_t nl = lslam3_landmark_count(f, 0);
    if (nl != o.ids.size()) return 1e9;
    // the whole covariance from the particle's dense block (test access through the public struct)
    const lslam3_particle_t *pt = &f->particle[0];
    const long n = 3 + 3 * (long)nl;
    for (long i = 0; i < n; i++) {
        worst = std::fmax(worst, std::fabs(pt->x[i] - o.x(i)) / 2e-4);
        for (long j = 0; j < n; j++) {
            const double want = o.P(i, j);
            const long lo = std::min(i, j), hi = std::max(i, j); // the packed upper triangle (src/densekf.h)
            const double got = pt->P[lo * LSLAM3_DENSE_DIM - lo * (lo + 1) / 2 + hi];
            const double tol = 0.01 * std::sqrt(o.P(i, i) * o.P(j, j)) + 1e-8;
            worst = std::fmax(worst, std::fabs(got - want) / tol);
        }
    }
    for (uint16_t i = 0; i < nl && check_ids; i++) {
        uint32_t id;
        lslam3_landmark_get(f, 0, i, nullptr, nullptr, &id);
        if (id != o.ids[i]) return 1e9;
    }
    return worst;
}

// run the core (aided, one particle) on drive d, optionally with observation `drop` of the last
// scan left out; the oracle follows the whole drive. Returns the worst deviation over the scans
// (only the last scan's when drop >= 0)
double run(const Drive &d, lslam3_params_t prm, int drop, double *logw_dev, int *landmarks = nullptr)
{
    auto *f = static_cast<lslam3_filter_t *>(std::calloc(1, sizeof(lslam3_filter_t)));
    prm.n_particles = 1;
    prm.motion = (uint32_t)d.motion;
    const float p0[3] = {0, 0, 0};
    const float R0[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    assert_int_equal(lslam3_init(f, &prm, p0, R0, 1), LSLAM_OK);
    Oracle o;
    o.x = VectorXd::Zero(3);
    o.P = MatrixXd::Zero(3, 3);
    double worst = 0.0, lw = 0.0;
    int last_scan = -1;
    for (size_t k = 0; k < d.steps.size(); k++)
        if (d.steps[k].scan) last_scan = (int)k;
    for (size_t k = 0; k < d.steps.size(); k++) {
        const Step &s = d.steps[k];
        const int64_t t = (int64_t)k * 100000;
        float Rg[9], u[6];
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++) Rg[3 * r + c] = (float)s.R(r, c);
        for (int i = 0; i < 6; i++) u[i] = (float)s.u[i];
        if (k > 0) predict(o, d, prm, d.steps[k - 1].u, d.steps[k - 1].R, d.dt);
        assert_int_equal(lslam3_control_aided(f, t, u, Rg), LSLAM_OK);
        if (s.scan) {
            std::vector<lslam3_obs_t> obs = s.obs;
            observe(o, prm, s.R, s.obs);
            if (drop >= 0 && (int)k == last_scan && drop < (int)obs.size()) obs.erase(obs.begin() + drop);
            g_wrap_calls = 0;
            assert_int_equal(lslam3_observe(f, t, obs.data(), (uint16_t)obs.size(), NULL), LSLAM_OK);
            assert_int_equal(g_wrap_calls, 1);
            lw += g_logw0; // one particle: its weight before normalisation is this scan's factor
            if (drop < 0 || (int)k == last_scan) {
                worst = std::fmax(worst, compare(f, o, prm.known_association != 0));
                if (logw_dev != nullptr) *logw_dev = std::fmax(*logw_dev, std::fabs(lw - o.logw));
            }
        }
    }
    if (landmarks != nullptr) *landmarks = lslam3_landmark_count(f, 0);
    std::free(f);
    return worst;
}

void equals_oracle(int motion, int known, int proposal = 0)
{
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.kind = LSLAM_FILTER_LSLAM_EXACT; // the bounded variant's equality while it freezes nothing: test_filter3
    prm.known_association = (uint8_t)known;
    prm.rotation_proposal = (uint8_t)proposal; // given the rotation its deviation is 0: the same filter
    if (!known) prm.gate_chi2 = prm.new_chi2 = 20.0f; // at 14.2 (99.73 %) one of ~460 true pairs falls outside
    prm.sigma_v_mps[1] = 0.03f;
    prm.sigma_v_mps[2] = 0.02f;
    const Drive d = make_drive(motion, prm, 7);
    size_t nobs = 0;
    for (const auto &s : d.steps) nobs += s.obs.size();
    double lwd = 0.0;
    int nl = 0;
    const double worst = run(d, prm, -1, &lwd, &nl);
    std::printf("  %s, %s association%s: %zu observations of %d landmarks; worst deviation %.3f of the tolerance, "
                "log weight %.2e\n",
                motion == LSLAM3_MOTION_AIRPLANE ? "airplane" : "rigid body", known ? "known" : "unknown",
                proposal ? ", rotation proposal" : "", nobs, nl, worst, lwd);
    assert_true(nobs > 300 && nl > 15);
    assert_true(worst < 1.0);
    assert_true(lwd < 2e-3);
}

} // namespace

extern "C" float __real_lslam_pf_normalise(lslam_pf_t *pf, int *all_faulted);
extern "C" float __wrap_lslam_pf_normalise(lslam_pf_t *pf, int *all_faulted)
{
    g_logw0 = pf->logw[0];
    g_wrap_calls++;
    return __real_lslam_pf_normalise(pf, all_faulted);
}

static void airplane_equals_full_kalman_filter(void **state)
{
    (void)state;
    equals_oracle(LSLAM3_MOTION_AIRPLANE, 1);
    equals_oracle(LSLAM3_MOTION_AIRPLANE, 1, 1);
}

static void rigid_body_equals_full_kalman_filter(void **state)
{
    (void)state;
    equals_oracle(LSLAM3_MOTION_RIGID, 1);
    equals_oracle(LSLAM3_MOTION_RIGID, 1, 1);
}

// unknown association on the same drives: every observation finds its landmark by likelihood
// (the landmarks are unambiguous at this noise), so the filter is again the oracle's
static void unknown_association_finds_the_oracles_pairs(void **state)
{
    (void)state;
    equals_oracle(LSLAM3_MOTION_AIRPLANE, 0);
    equals_oracle(LSLAM3_MOTION_RIGID, 0);
}

// the ignore band (gate_chi2 < d2 < new_chi2): the observation neither updates nor starts a
// landmark, and weighs its particle like a new one (p0, the density at new_chi2), so that a
// particle cannot gain weight by failing to explain what it sees
static void an_ignored_observation_weighs_p0(void **state)
{
    (void)state;
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.kind = LSLAM_FILTER_LSLAM_EXACT;
    prm.n_particles = 1;
    prm.gate_chi2 = 1.0f;
    prm.new_chi2 = 100.0f;
    auto *f = static_cast<lslam3_filter_t *>(std::calloc(1, sizeof(lslam3_filter_t)));
    const float p0[3] = {0, 0, 0};
    const float R0[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    assert_int_equal(lslam3_init(f, &prm, p0, R0, 1), LSLAM_OK);
    lslam3_obs_t o = {3.0f, 0.2f, 0.1f, LSLAM_ID_UNKNOWN};
    assert_int_equal(lslam3_observe(f, 0, &o, 1, NULL), LSLAM_OK);
    assert_int_equal(lslam3_landmark_count(f, 0), 1);
    o.range_m = 3.5f; // 0.5 m off: d2 about 12, inside (1, 100)
    assert_int_equal(lslam3_observe(f, 100000, &o, 1, NULL), LSLAM_OK);
    assert_int_equal(lslam3_landmark_count(f, 0), 1);
    assert_int_equal(lslam3_counters(f)->ignored, 1);
    assert_int_equal(lslam3_counters(f)->updates, 0);
    Vector3d zb;
    Matrix3d Qb;
    sph(o.range_m, o.az_rad, o.el_rad, prm.sigma_range_m, prm.sigma_az_rad, prm.sigma_el_rad, zb, Qb);
    const double want = -0.5 * prm.new_chi2 - 1.5 * std::log(2 * M_PI) - 0.5 * std::log(Qb.determinant());
    std::printf("  ignored: log weight %.4f, p0 %.4f\n", g_logw0, want);
    assert_true(std::fabs(g_logw0 - want) < 1e-3);
    std::free(f);
}

// the comparison can fail: one observation of the last scan dropped
static void oracle_check_is_sensitive(void **state)
{
    (void)state;
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.kind = LSLAM_FILTER_LSLAM_EXACT;
    prm.known_association = 1;
    const Drive d = make_drive(LSLAM3_MOTION_AIRPLANE, prm, 7);
    const double worst = run(d, prm, 0, nullptr);
    std::printf("  one observation dropped: %.1f x the tolerance\n", worst);
    assert_true(worst > 10.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(airplane_equals_full_kalman_filter),
        cmocka_unit_test(rigid_body_equals_full_kalman_filter),
        cmocka_unit_test(unknown_association_finds_the_oracles_pairs),
        cmocka_unit_test(an_ignored_observation_weighs_p0),
        cmocka_unit_test(oracle_check_is_sensitive),
    };
    return cmocka_run_group_tests_name("oracle3", tests, NULL, NULL);
}
