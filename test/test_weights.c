/* Weights and association distances against the predictive distribution, written here in double
 * from the particle's state just before the scan:
 *  - a matched observation multiplies the weight by its predictive density N(y; 0, S) (dense
 *    L-SLAM with and without the heading proposal, whose heading deviation eta is marginalised;
 *    FastSLAM 1.0; FastSLAM 2.0 with its pose uncertainty);
 *  - a new landmark and an ignored observation multiply it by p0 = N at the new-landmark
 *    threshold (new_chi2, set apart from gate_chi2 here) with the variant's measurement noise;
 *  - the association's Mahalanobis distance is y^T S^-1 y for an active landmark, a frozen one,
 *    and with the heading deviation;
 *  - FastSLAM's landmark EKF lands on the information-form update.
 * The log weight before normalisation is read by wrapping lslam_pf_normalise at link time
 * (-Wl,--wrap; nothing in the core is there for the test). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "densekf.h"
#include "helpers.h"
#include "internal.h"

static float g_logw[LSLAM_MAX_PARTICLES];

float __real_lslam_pf_normalise(lslam_pf_t *pf, int *all_faulted);
float __wrap_lslam_pf_normalise(lslam_pf_t *pf, int *all_faulted);
float __wrap_lslam_pf_normalise(lslam_pf_t *pf, int *all_faulted)
{
    memcpy(g_logw, pf->logw, sizeof(float) * pf->n);
    return __real_lslam_pf_normalise(pf, all_faulted);
}

static const lslam_pose_t k_start = {1.0f, -2.0f, 0.5f};

typedef struct {
    double y[2];
    double S[2][2];
} pred_t;

static double ll_of(const pred_t *p, double *d2)
{
    const double det = p->S[0][0] * p->S[1][1] - p->S[0][1] * p->S[1][0];
    const double q = (p->S[1][1] * p->y[0] * p->y[0] - 2.0 * p->S[0][1] * p->y[0] * p->y[1] +
                      p->S[0][0] * p->y[1] * p->y[1]) / det;
    if (d2 != NULL) *d2 = q;
    return -0.5 * q - log(2.0 * M_PI) - 0.5 * log(det);
}

static double wrapd(double a)
{
    while (a > M_PI) a -= 2 * M_PI;
    while (a <= -M_PI) a += 2 * M_PI;
    return a;
}

/* dense L-SLAM: z = R(phi) (r, b) - the relative position - is theta - p - J eta + noise, with
 * J = dR/dphi (r, b) and eta the heading deviation (variance hp[0], covariance hp[1..2] with p,
 * none with the landmarks); theta active (dense block) or frozen (its marginal) */
static pred_t dense_pred(const lslam_filter_t *f, const lslam_particle_t *pt, lslam_obs_t o, uint16_t l, int eta)
{
    const double phi = pt->pose[2], al = phi + o.bearing_rad, r = o.range_m;
    const double z[2] = {r * cos(al), r * sin(al)};
    const double Jm[2][2] = {{cos(al), -r * sin(al)}, {sin(al), r * cos(al)}};
    const double sd2 = (double)f->prm.sigma_range_m * f->prm.sigma_range_m;
    const double sb2 = (double)f->prm.sigma_bearing_rad * f->prm.sigma_bearing_rad;
    /* variables v = [p (2), theta (2), eta]; H = [-I, I, -J] */
    double C[5][5] = {{0}};
    const uint16_t st = f->dense_stride;
    const lslam_landmark_t *lm = &pt->lm[l];
    const int a = lm->slot != LSLAM_NONE ? 2 + 2 * lm->slot : -1;
    const int idx[4] = {0, 1, a, a + 1};
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            if (i < 2 && j < 2) {
                C[i][j] = lslam_dkf_get(pt->P, st, (uint32_t)idx[i], (uint32_t)idx[j]);
            } else if (a >= 0) {
                C[i][j] = lslam_dkf_get(pt->P, st, (uint32_t)idx[i], (uint32_t)idx[j]);
            } else if (i >= 2 && j >= 2) {
                const float Pl[2][2] = {{lm->P[0], lm->P[1]}, {lm->P[1], lm->P[2]}};
                C[i][j] = Pl[i - 2][j - 2];
            }
        }
    double th[2];
    if (a >= 0) {
        th[0] = pt->x[a];
        th[1] = pt->x[a + 1];
    } else {
        th[0] = lm->m[0];
        th[1] = lm->m[1];
    }
    if (eta) {
        C[4][4] = pt->hp[0];
        C[0][4] = C[4][0] = pt->hp[1];
        C[1][4] = C[4][1] = pt->hp[2];
    }
    const double J[2] = {-z[1], z[0]};
    const double H[2][5] = {{-1, 0, 1, 0, -J[0]}, {0, -1, 0, 1, -J[1]}};
    pred_t p;
    p.y[0] = z[0] - (th[0] - pt->x[0]);
    p.y[1] = z[1] - (th[1] - pt->x[1]);
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) {
            double s = Jm[i][0] * Jm[j][0] * sd2 + Jm[i][1] * Jm[j][1] * sb2;
            for (int u = 0; u < 5; u++)
                for (int w = 0; w < 5; w++) s += H[i][u] * C[u][w] * H[j][w];
            p.S[i][j] = s;
        }
    return p;
}

/* FastSLAM: range-bearing space; the pose's covariance enters with FastSLAM 2.0 */
static pred_t fs_pred(const lslam_filter_t *f, const lslam_particle_t *pt, lslam_obs_t o, uint16_t l, int with_pose)
{
    const lslam_landmark_t *lm = &pt->lm[l];
    const double dx = lm->m[0] - pt->pose[0], dy = lm->m[1] - pt->pose[1], q = dx * dx + dy * dy, r = sqrt(q);
    const double Ht[2][2] = {{dx / r, dy / r}, {-dy / q, dx / q}};
    const double Hx[2][3] = {{-dx / r, -dy / r, 0}, {dy / q, -dx / q, -1}};
    const double Pl[2][2] = {{lm->P[0], lm->P[1]}, {lm->P[1], lm->P[2]}};
    const float *X = pt->Ppose;
    const double Pp[3][3] = {{X[0], X[1], X[2]}, {X[1], X[3], X[4]}, {X[2], X[4], X[5]}};
    pred_t p;
    p.y[0] = o.range_m - r;
    p.y[1] = wrapd(o.bearing_rad - wrapd(atan2(dy, dx) - pt->pose[2]));
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) {
            double s = i == j ? (i == 0 ? (double)f->prm.sigma_range_m * f->prm.sigma_range_m
                                        : (double)f->prm.sigma_bearing_rad * f->prm.sigma_bearing_rad)
                              : 0.0;
            for (int u = 0; u < 2; u++)
                for (int w = 0; w < 2; w++) s += Ht[i][u] * Pl[u][w] * Ht[j][w];
            if (with_pose)
                for (int u = 0; u < 3; u++)
                    for (int w = 0; w < 3; w++) s += Hx[i][u] * Pp[u][w] * Hx[j][w];
            p.S[i][j] = s;
        }
    return p;
}

/* the joint predictive log density of two observations (of landmarks 0 and 1) from the state:
 * dense L-SLAM over v = [p, theta_0, theta_1, eta], FastSLAM 2.0 over [pose, m_0, m_1] (the pose is
 * shared), FastSLAM 1.0 the sum (given the pose the landmarks are independent) */
static double joint_ll(const lslam_filter_t *f, const lslam_obs_t o[2])
{
    const lslam_particle_t *pt = &f->particle[0];
    const lslam_filter_kind_t kind = f->prm.kind;
    double H[4][7] = {{0}}, C[7][7] = {{0}}, R[4][4] = {{0}}, y[4];
    int nv;
    const double sd2 = (double)f->prm.sigma_range_m * f->prm.sigma_range_m;
    const double sb2 = (double)f->prm.sigma_bearing_rad * f->prm.sigma_bearing_rad;
    if (kind == LSLAM_FILTER_FASTSLAM1) {
        pred_t a = fs_pred(f, pt, o[0], 0, 0), b = fs_pred(f, pt, o[1], 1, 0);
        return ll_of(&a, NULL) + ll_of(&b, NULL);
    }
    if (kind == LSLAM_FILTER_FASTSLAM2) {
        nv = 7;
        const float *X = pt->Ppose;
        const double Pp[3][3] = {{X[0], X[1], X[2]}, {X[1], X[3], X[4]}, {X[2], X[4], X[5]}};
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) C[i][j] = Pp[i][j];
        for (int j = 0; j < 2; j++) {
            const lslam_landmark_t *lm = &pt->lm[j];
            const double dx = lm->m[0] - pt->pose[0], dy = lm->m[1] - pt->pose[1], q = dx * dx + dy * dy, r = sqrt(q);
            const double Ht[2][2] = {{dx / r, dy / r}, {-dy / q, dx / q}};
            const double Hx[2][3] = {{-dx / r, -dy / r, 0}, {dy / q, -dx / q, -1}};
            C[3 + 2 * j][3 + 2 * j] = lm->P[0];
            C[3 + 2 * j][4 + 2 * j] = C[4 + 2 * j][3 + 2 * j] = lm->P[1];
            C[4 + 2 * j][4 + 2 * j] = lm->P[2];
            for (int r2 = 0; r2 < 2; r2++) {
                for (int c = 0; c < 3; c++) H[2 * j + r2][c] = Hx[r2][c];
                for (int c = 0; c < 2; c++) H[2 * j + r2][3 + 2 * j + c] = Ht[r2][c];
            }
            y[2 * j] = o[j].range_m - r;
            y[2 * j + 1] = wrapd(o[j].bearing_rad - wrapd(atan2(dy, dx) - pt->pose[2]));
            R[2 * j][2 * j] = sd2;
            R[2 * j + 1][2 * j + 1] = sb2;
        }
    } else {
        nv = 7; /* [p, theta_0, theta_1, eta] */
        const uint16_t st = f->dense_stride;
        int idx[6] = {0, 1, 0, 0, 0, 0};
        for (int j = 0; j < 2; j++) {
            const int a = 2 + 2 * pt->lm[j].slot;
            assert_true(pt->lm[j].slot != LSLAM_NONE);
            idx[2 + 2 * j] = a;
            idx[3 + 2 * j] = a + 1;
        }
        for (int i = 0; i < 6; i++)
            for (int j = 0; j < 6; j++) C[i][j] = lslam_dkf_get(pt->P, st, (uint32_t)idx[i], (uint32_t)idx[j]);
        if (f->prm.heading_proposal) {
            C[6][6] = pt->hp[0];
            C[0][6] = C[6][0] = pt->hp[1];
            C[1][6] = C[6][1] = pt->hp[2];
        }
        for (int j = 0; j < 2; j++) {
            const double al = pt->pose[2] + o[j].bearing_rad, r = o[j].range_m;
            const double z[2] = {r * cos(al), r * sin(al)};
            const double Jm[2][2] = {{cos(al), -r * sin(al)}, {sin(al), r * cos(al)}};
            for (int r2 = 0; r2 < 2; r2++) {
                H[2 * j + r2][r2] = -1;
                H[2 * j + r2][2 + 2 * j + r2] = 1;
                y[2 * j + r2] = z[r2] - (pt->x[idx[2 + 2 * j + r2]] - pt->x[r2]);
                for (int c = 0; c < 2; c++) R[2 * j + r2][2 * j + c] = Jm[r2][0] * Jm[c][0] * sd2 + Jm[r2][1] * Jm[c][1] * sb2;
            }
            H[2 * j][6] = z[1]; /* -J, J = (-z_y, z_x) */
            H[2 * j + 1][6] = -z[0];
        }
    }
    /* S = H C H^T + R; log N(y; 0, S) by Cholesky */
    double S[4][4];
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            double v = R[i][j];
            for (int a = 0; a < nv; a++)
                for (int b = 0; b < nv; b++) v += H[i][a] * C[a][b] * H[j][b];
            S[i][j] = v;
        }
    double L[4][4] = {{0}}, logdet = 0;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j <= i; j++) {
            double v = S[i][j];
            for (int k = 0; k < j; k++) v -= L[i][k] * L[j][k];
            if (i == j) {
                assert_true(v > 0);
                L[i][i] = sqrt(v);
                logdet += 2 * log(L[i][i]);
            } else {
                L[i][j] = v / L[j][j];
            }
        }
    double u[4], q = 0;
    for (int i = 0; i < 4; i++) {
        double v = y[i];
        for (int k = 0; k < i; k++) v -= L[i][k] * u[k];
        u[i] = v / L[i][i];
        q += u[i] * u[i];
    }
    return -0.5 * q - 2.0 * log(2.0 * M_PI) - 0.5 * logdet;
}

static pred_t pred_of(const lslam_filter_t *f, lslam_obs_t o, uint16_t l)
{
    const lslam_particle_t *pt = &f->particle[0];
    switch (f->prm.kind) {
    case LSLAM_FILTER_FASTSLAM1: return fs_pred(f, pt, o, l, 0);
    case LSLAM_FILTER_FASTSLAM2: return fs_pred(f, pt, o, l, 1);
    default: return dense_pred(f, pt, o, l, f->prm.heading_proposal != 0u);
    }
}

/* log p0: the density at the new-landmark threshold with the variant's measurement covariance */
static double log_p0(const lslam_filter_t *f, lslam_obs_t o)
{
    const double sd2 = (double)f->prm.sigma_range_m * f->prm.sigma_range_m;
    const double sb2 = (double)f->prm.sigma_bearing_rad * f->prm.sigma_bearing_rad;
    const int rb = f->prm.kind == LSLAM_FILTER_FASTSLAM1 || f->prm.kind == LSLAM_FILTER_FASTSLAM2;
    const double det = rb ? sd2 * sb2 : sd2 * sb2 * (double)o.range_m * o.range_m;
    return -0.5 * f->prm.new_chi2 - log(2.0 * M_PI) - 0.5 * log(det);
}

typedef struct {
    lslam_filter_kind_t kind;
    uint8_t proposal;
} config_t;

static const config_t k_configs[] = {{LSLAM_FILTER_LSLAM, 0},      {LSLAM_FILTER_LSLAM, 1},
                                     {LSLAM_FILTER_LSLAM_EXACT, 1}, {LSLAM_FILTER_FASTSLAM1, 0},
                                     {LSLAM_FILTER_FASTSLAM2, 0}};

/* a drive at heading 0.5 with a curve, so that the robot's covariance has every entry; scan 1
 * maps two landmarks; the controls up to time t_scan follow */
static void start_drive(lslam_filter_t *f, lslam_params_t *p, config_t c, int known)
{
    bicycle_params(p, c.kind, 1);
    p->heading_proposal = c.proposal;
    p->known_association = (uint8_t)known;
    p->gate_chi2 = 6.0f;
    p->new_chi2 = 14.0f;
    assert_int_equal(lslam_init(f, p, &k_start, 7), LSLAM_OK);
    for (int k = 0; k <= 10; k++) assert_int_equal(lslam_control(f, k * 50000, 2.0f, 0.1f), LSLAM_OK);
    lslam_flush_motion(f); /* read below from the particle itself */
}

static lslam_obs_t obs_from(const lslam_particle_t *pt, double x, double y, uint32_t id)
{
    const double pose[3] = {pt->pose[0], pt->pose[1], pt->pose[2]};
    return obs_of(pose, x, y, id);
}

static void matched_weight_is_the_predictive_density(void **state)
{
    lslam_filter_t *f = *state;
    for (size_t c = 0; c < sizeof(k_configs) / sizeof(k_configs[0]); c++) {
        lslam_params_t p;
        start_drive(f, &p, k_configs[c], 1);
        const lslam_particle_t *pt = &f->particle[0];
        lslam_obs_t o[2] = {obs_from(pt, 9.0, 3.0, 1u), obs_from(pt, 6.0, -5.0, 2u)};
        assert_int_equal(lslam_observe(f, 500000, o, 2, NULL), LSLAM_OK);
        for (int k = 11; k <= 20; k++) assert_int_equal(lslam_control(f, k * 50000, 2.0f, 0.1f), LSLAM_OK);
        lslam_flush_motion(f); /* read below from the particle itself */
        /* landmark 1 seen again, with a residual */
        lslam_obs_t m = obs_from(pt, 9.0, 3.0, 1u);
        m.range_m += 0.15f;
        m.bearing_rad -= 0.02f;
        const pred_t pr = pred_of(f, m, 0);
        const double expect = ll_of(&pr, NULL);
        assert_int_equal(lslam_observe(f, 1000000, &m, 1, NULL), LSLAM_OK);
        assert_int_equal(f->cnt.matched, 1);
        print_message("  %s (proposal %d): log weight %.5f, predictive %.5f\n", lslam_filter_name(p.kind),
                      p.heading_proposal, g_logw[0], expect);
        assert_true(fabs(g_logw[0] - expect) < 2e-3 * (fabs(expect) + 1));
        /* both landmarks at once: the weight is their joint predictive density (sequential
         * updates, each with the state the previous one left) */
        for (int k = 21; k <= 30; k++) assert_int_equal(lslam_control(f, k * 50000, 2.0f, 0.1f), LSLAM_OK);
        lslam_flush_motion(f); /* read below from the particle itself */
        lslam_obs_t two[2] = {obs_from(pt, 9.0, 3.0, 1u), obs_from(pt, 6.0, -5.0, 2u)};
        two[0].range_m -= 0.1f;
        two[1].bearing_rad += 0.02f;
        const double joint = joint_ll(f, two);
        assert_int_equal(lslam_observe(f, 1500000, two, 2, NULL), LSLAM_OK);
        assert_int_equal(f->cnt.matched, 3);
        print_message("  %s (proposal %d), two at once: log weight %.5f, joint predictive %.5f\n",
                      lslam_filter_name(p.kind), p.heading_proposal, g_logw[0], joint);
        assert_true(fabs(g_logw[0] - joint) < 2e-3 * (fabs(joint) + 1));
    }
}

static void new_and_ignored_weigh_p0(void **state)
{
    lslam_filter_t *f = *state;
    const config_t more[] = {{LSLAM_FILTER_LSLAM, 1}, {LSLAM_FILTER_FASTSLAM1, 0}, {LSLAM_FILTER_FASTSLAM2, 0},
                             {LSLAM_FILTER_LSLAM_PAPER, 0}};
    for (size_t c = 0; c < sizeof(more) / sizeof(more[0]); c++) {
        lslam_params_t p;
        start_drive(f, &p, more[c], 0);
        const lslam_particle_t *pt = &f->particle[0];
        const lslam_obs_t o = obs_from(pt, 9.0, 3.0, LSLAM_ID_UNKNOWN);
        assert_int_equal(lslam_observe(f, 500000, &o, 1, NULL), LSLAM_OK);
        assert_int_equal(f->cnt.new_landmarks, 1);
        assert_true(fabs(g_logw[0] - log_p0(f, o)) < 1e-3 * (fabs(log_p0(f, o)) + 1));
        if (p.kind == LSLAM_FILTER_LSLAM_PAPER) continue;
        assert_int_equal(lslam_control(f, 550000, 2.0f, 0.1f), LSLAM_OK);
        lslam_flush_motion(f); /* read below from the particle itself */
        /* an observation at Mahalanobis distance^2 10 from the landmark: between the gate (6)
         * and the new-landmark threshold (14), ignored and weighed by p0 */
        lslam_obs_t q = obs_from(pt, 9.0, 3.0, LSLAM_ID_UNKNOWN);
        pred_t pr = pred_of(f, q, 0);
        const double det = pr.S[0][0] * pr.S[1][1] - pr.S[0][1] * pr.S[0][1];
        const int rb = p.kind != LSLAM_FILTER_LSLAM;
        if (rb) {
            q.range_m += (float)sqrt(10.0 / (pr.S[1][1] / det)); /* along the range */
        } else { /* along the line of sight */
            const double al = pt->pose[2] + q.bearing_rad, u[2] = {cos(al), sin(al)};
            const double Si[2][2] = {{pr.S[1][1] / det, -pr.S[0][1] / det}, {-pr.S[0][1] / det, pr.S[0][0] / det}};
            const double uu = u[0] * (Si[0][0] * u[0] + Si[0][1] * u[1]) + u[1] * (Si[1][0] * u[0] + Si[1][1] * u[1]);
            q.range_m += (float)sqrt(10.0 / uu);
        }
        double d2;
        pr = pred_of(f, q, 0);
        ll_of(&pr, &d2);
        assert_true(d2 > 8.0 && d2 < 12.0);
        assert_int_equal(lslam_observe(f, 550000, &q, 1, NULL), LSLAM_OK);
        assert_int_equal(f->cnt.ignored, 1);
        assert_int_equal(f->scratch.as.decision[0], DEC_IGNORE);
        print_message("  %s: ignored at d2 %.2f: log weight %.5f, log p0 %.5f\n", lslam_filter_name(p.kind), d2,
                      g_logw[0], log_p0(f, q));
        assert_true(fabs(g_logw[0] - log_p0(f, q)) < 1e-3 * (fabs(log_p0(f, q)) + 1));
    }
}

static void association_distance_is_the_predictive_mahalanobis(void **state)
{
    lslam_filter_t *f = *state;
    for (int proposal = 0; proposal < 2; proposal++) {
        for (int frozen = 0; frozen < 2; frozen++) {
            lslam_params_t p;
            const config_t c = {LSLAM_FILTER_LSLAM, (uint8_t)proposal};
            start_drive(f, &p, c, 1);
            f->prm.active_window = 1; /* a landmark not seen in a scan is frozen */
            const lslam_particle_t *pt = &f->particle[0];
            lslam_obs_t o[2] = {obs_from(pt, 9.0, 3.0, 1u), obs_from(pt, 6.0, -5.0, 2u)};
            assert_int_equal(lslam_observe(f, 500000, o, 2, NULL), LSLAM_OK);
            if (frozen) {
                assert_int_equal(lslam_control(f, 550000, 2.0f, 0.1f), LSLAM_OK);
                lslam_flush_motion(f); /* read below from the particle itself */
                lslam_obs_t b = obs_from(pt, 6.0, -5.0, 2u);
                assert_int_equal(lslam_observe(f, 550000, &b, 1, NULL), LSLAM_OK);
                assert_true(pt->lm[0].slot == LSLAM_NONE);
            }
            for (int k = 12; k <= 20; k++) assert_int_equal(lslam_control(f, k * 50000, 2.0f, 0.1f), LSLAM_OK);
            lslam_flush_motion(f); /* read below from the particle itself */
            if (proposal) assert_true(pt->hp[0] > 0.0f && pt->hp[1] != 0.0f);
            lslam_obs_t m = obs_from(pt, 9.0, 3.0, 1u);
            m.range_m += 0.2f;
            m.bearing_rad += 0.03f;
            double d2;
            const pred_t pr = pred_of(f, m, 0);
            ll_of(&pr, &d2);
            assert_int_equal(lslam_observe(f, 1000000, &m, 1, NULL), LSLAM_OK);
            print_message("  proposal %d frozen %d: d2 %.5f, predictive %.5f\n", proposal, frozen,
                          f->scratch.as.min_d2[0], d2);
            assert_true(fabs(f->scratch.as.min_d2[0] - d2) < 2e-4 * (d2 + 1));
        }
    }
}

static void landmark_ekf_is_the_information_update(void **state)
{
    lslam_filter_t *f = *state;
    lslam_params_t p;
    const config_t c = {LSLAM_FILTER_FASTSLAM1, 0};
    start_drive(f, &p, c, 1);
    const lslam_particle_t *pt = &f->particle[0];
    lslam_obs_t o = obs_from(pt, 9.0, 3.0, 1u);
    assert_int_equal(lslam_observe(f, 500000, &o, 1, NULL), LSLAM_OK);
    for (int k = 11; k <= 20; k++) assert_int_equal(lslam_control(f, k * 50000, 2.0f, 0.1f), LSLAM_OK);
    lslam_flush_motion(f); /* read below from the particle itself */
    lslam_obs_t m = obs_from(pt, 9.0, 3.0, 1u);
    m.range_m += 0.1f;
    m.bearing_rad -= 0.015f;
    const lslam_landmark_t lm_before = pt->lm[0], *lm = &lm_before;
    const double dx = lm->m[0] - pt->pose[0], dy = lm->m[1] - pt->pose[1], q = dx * dx + dy * dy, r = sqrt(q);
    const double H[2][2] = {{dx / r, dy / r}, {-dy / q, dx / q}};
    const double Ri[2] = {1.0 / ((double)p.sigma_range_m * p.sigma_range_m),
                          1.0 / ((double)p.sigma_bearing_rad * p.sigma_bearing_rad)};
    const double y[2] = {m.range_m - r, wrapd(m.bearing_rad - wrapd(atan2(dy, dx) - pt->pose[2]))};
    /* information form: P+ = (P^-1 + H^T R^-1 H)^-1, m+ = m + P+ H^T R^-1 y */
    const double P0[2][2] = {{lm->P[0], lm->P[1]}, {lm->P[1], lm->P[2]}};
    const double d0 = P0[0][0] * P0[1][1] - P0[0][1] * P0[0][1];
    double I[2][2] = {{P0[1][1] / d0, -P0[0][1] / d0}, {-P0[0][1] / d0, P0[0][0] / d0}};
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) I[i][j] += H[0][i] * Ri[0] * H[0][j] + H[1][i] * Ri[1] * H[1][j];
    const double dI = I[0][0] * I[1][1] - I[0][1] * I[1][0];
    const double Pn[2][2] = {{I[1][1] / dI, -I[0][1] / dI}, {-I[1][0] / dI, I[0][0] / dI}};
    const double g[2] = {H[0][0] * Ri[0] * y[0] + H[1][0] * Ri[1] * y[1], H[0][1] * Ri[0] * y[0] + H[1][1] * Ri[1] * y[1]};
    const double mn[2] = {lm->m[0] + Pn[0][0] * g[0] + Pn[0][1] * g[1], lm->m[1] + Pn[1][0] * g[0] + Pn[1][1] * g[1]};
    assert_int_equal(lslam_observe(f, 1000000, &m, 1, NULL), LSLAM_OK);
    lslam_landmark_est_t e;
    assert_int_equal(lslam_landmark_get(f, 0, 0, &e), LSLAM_OK);
    assert_true(fabs(e.m[0] - mn[0]) < 1e-4 && fabs(e.m[1] - mn[1]) < 1e-4);
    assert_true(fabs(e.P[0] - Pn[0][0]) < 1e-3 * Pn[0][0]);
    assert_true(fabs(e.P[1] - Pn[0][1]) < 1e-3 * sqrt(Pn[0][0] * Pn[1][1]));
    assert_true(fabs(e.P[2] - Pn[1][1]) < 1e-3 * Pn[1][1]);
    assert_true(fabs(mn[0] - lm->m[0]) + fabs(mn[1] - lm->m[1]) > 1e-2); /* the update moved it */
}

static int setup(void **state)
{
    *state = new_filter();
    return *state == NULL;
}

static int teardown(void **state)
{
    free(*state);
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(matched_weight_is_the_predictive_density),
        cmocka_unit_test(new_and_ignored_weigh_p0),
        cmocka_unit_test(association_distance_is_the_predictive_mahalanobis),
        cmocka_unit_test(landmark_ekf_is_the_information_update),
    };
    return cmocka_run_group_tests_name("weights", tests, setup, teardown);
}
