/* The 6-DoF association's statistics against double-precision references over random states:
 * the Mahalanobis distance, the log-likelihood and the decision (match below the gate, ignored
 * between the gate and the new-landmark threshold, new beyond) of one observation against one
 * landmark, for
 * - L-SLAM with the rotation proposal, the landmark active (correlated with the position) or
 *   frozen: the innovation z - (theta - p) with z = R exp([eta]x) z_b, its covariance from the
 *   particle's joint Gaussian of (p, theta, eta) - P_tt - P_tp - P_pt + P_pp + R Q R^T
 *   + J Seta J^T - Cpe J^T - J Cpe^T (J = [z]x R), with Cov(p, theta) and Cov(p, eta)
 *   random and asymmetric;
 * - FastSLAM 1.0 and 2.0 (point and spherical observations): the innovation in the sensor's own
 *   space, its covariance Jm Pm Jm^T + Jx Sg Jx^T + Rn with the Jacobians taken by central
 *   differences of the measurement function (not the filter's closed forms), the pose Gaussian
 *   Sg over (p, the rotation deviation) random with an asymmetric cross block.
 * The filter is set up by its own calls (one landmark), then its state is overwritten with the
 * random draw (white box: the particle's fields) and one scan is observed. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "assoc_core.h"
#include "helpers.h"
#include "helpers3.h"
#include "internal3.h"
#include "lslam/filter3.h"
#include "lslam/model3.h"

#define DRAWS 300

/* ---- a small double toolbox ------------------------------------------------------------------ */

static uint64_t g_rng = 0x9e3779b97f4a7c15ull;

/* a random n x n SPD matrix (row-major, n <= 6) with variances about s^2: A A^T / n + 0.05 s^2 I,
 * so every correlation can be large and the matrix stays well conditioned */
static void rand_spd(int n, double s, double *M)
{
    double A[36];
    for (int i = 0; i < n * n; i++) A[i] = s * d_gauss(&g_rng);
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++) {
            double v = 0;
            for (int k = 0; k < n; k++) v += A[n * i + k] * A[n * j + k];
            M[n * i + j] = v / n + (i == j ? 0.05 * s * s : 0.0);
        }
    }
}

static void rand_rotation(double R[9])
{
    const double a[3] = {2.0 * d_gauss(&g_rng), 2.0 * d_gauss(&g_rng), 2.0 * d_gauss(&g_rng)};
    const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    d3_turn(I, a, R);
}

static double det3(const double S[9])
{
    return S[0] * (S[4] * S[8] - S[5] * S[7]) - S[1] * (S[3] * S[8] - S[5] * S[6]) + S[2] * (S[3] * S[7] - S[4] * S[6]);
}

/* d2 = y^T S^-1 y and the Gaussian log density of y */
static void gauss_eval(const double S[9], const double y[3], double *d2, double *ll)
{
    const double det = det3(S);
    double I[9];
    for (int c = 0; c < 3; c++) {
        for (int d = 0; d < 3; d++) {
            const int c1 = (d + 1) % 3, c2 = (d + 2) % 3, r1 = (c + 1) % 3, r2 = (c + 2) % 3;
            I[3 * c + d] = (S[3 * c1 + r1] * S[3 * c2 + r2] - S[3 * c1 + r2] * S[3 * c2 + r1]) / det;
        }
    }
    double q = 0;
    for (int c = 0; c < 3; c++)
        for (int d = 0; d < 3; d++) q += y[c] * I[3 * c + d] * y[d];
    *d2 = q;
    *ll = -0.5 * (q + log(det) + 3.0 * log(6.283185307179586));
}

/* the lower Cholesky factor of a 3 x 3 SPD matrix */
static void chol3(const double S[9], double L[9])
{
    memset(L, 0, 9 * sizeof(double));
    L[0] = sqrt(S[0]);
    L[3] = S[3] / L[0];
    L[6] = S[6] / L[0];
    L[4] = sqrt(S[4] - L[3] * L[3]);
    L[7] = (S[7] - L[6] * L[3]) / L[4];
    L[8] = sqrt(S[8] - L[6] * L[6] - L[7] * L[7]);
}

/* an innovation at a chosen Mahalanobis distance: y = L u, |u| uniform in [0, 4.2] (d2 over
 * [0, 17.6], across the gate 7.81 and the new-landmark threshold 11.34 of 3 dof) */
static void innovation_at(const double S[9], double y[3])
{
    double L[9];
    chol3(S, L);
    double u[3] = {d_gauss(&g_rng), d_gauss(&g_rng), d_gauss(&g_rng)};
    const double n = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]), r = 4.2 * d_unif(&g_rng);
    for (int c = 0; c < 3; c++) u[c] *= r / n;
    for (int c = 0; c < 3; c++) y[c] = L[3 * c] * u[0] + L[3 * c + 1] * u[1] + L[3 * c + 2] * u[2];
}

static size_t sym(int c, int d)
{
    const int a = c < d ? c : d, b = c < d ? d : c;
    return (size_t)(a == 0 ? b : a + b + 1);
}

/* ---- the judge --------------------------------------------------------------------------------- */

typedef struct {
    int evaluated; /* the filter's min_d2 finite */
    int agree;     /* decisions that agree with the reference's */
    int decided;   /* draws whose reference d2 is not within 1e-3 of a threshold */
    int counts[3]; /* reference decisions: match, ignore, new */
    double worst;  /* the largest relative d2 / ll error */
} judge_t;

static const float k_gate = 7.81f, k_new = 11.34f;

static void judge(judge_t *j, const lslam3_filter_t *f, double d2, double ll)
{
    const lslam_assoc_t *as = &f->as;
    const int want = d2 < k_gate ? LSLAM_DEC_MATCH : d2 <= k_new ? LSLAM_DEC_IGNORE : LSLAM_DEC_NEW;
    j->counts[want == LSLAM_DEC_MATCH ? 0 : want == LSLAM_DEC_IGNORE ? 1 : 2]++;
    const int near = fabs(d2 - k_gate) < 1e-3 * k_gate || fabs(d2 - k_new) < 1e-3 * k_new;
    if (!near) {
        j->decided++;
        if (as->decision[0] == want) j->agree++;
        else print_message("  decision %u, the reference's %d (d2 %.6f)\n", as->decision[0], want, d2);
    }
    if (isfinite((double)as->min_d2[0])) {
        j->evaluated++;
        const double e = fabs((double)as->min_d2[0] - d2) / (d2 + 1e-2);
        if (e > j->worst) j->worst = e;
        if (want == LSLAM_DEC_MATCH) {
            assert_true(as->n_pair == 1);
            const double el = fabs((double)as->pair[0].ll - ll) / (fabs(ll) + 1.0);
            if (el > j->worst) j->worst = el;
        }
    } else {
        assert_true(d2 > k_new); /* cut unevaluated: only beyond the new-landmark threshold */
    }
}

static void judge_done(const judge_t *j, const char *what)
{
    print_message("  %s: %d draws (%d match, %d ignored, %d new), %d evaluated, decisions %d of %d, "
                  "worst relative error %.2e\n",
                  what, DRAWS, j->counts[0], j->counts[1], j->counts[2], j->evaluated, j->agree, j->decided, j->worst);
    assert_int_equal(j->agree, j->decided);
    assert_true(j->counts[0] > DRAWS / 3 && j->counts[1] > DRAWS / 20 && j->counts[2] > DRAWS / 10);
    assert_true(j->worst < 5e-4);
}

/* ---- L-SLAM, the rotation proposal -------------------------------------------------------------- */

static lslam3_filter_t *one_landmark(lslam_filter_kind_t kind, int frozen, int points)
{
    lslam3_filter_t *f = calloc(1, sizeof(lslam3_filter_t));
    assert_non_null(f);
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.kind = kind;
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.n_particles = 1;
    prm.rotation_proposal = 1;
    prm.sampled_association = 0;
    prm.gate_chi2 = k_gate;
    prm.new_chi2 = k_new;
    prm.max_obs_range_m = 1000.0f;
    prm.active_window = (uint16_t)(frozen ? 1 : 0);
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
    const float u[6] = {0.5f, 0.1f, 0.0f, 0.05f, 0.0f, 0.1f};
    assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
    if (points) {
        const lslam3_point_t pt = {{2.0f, 0.5f, 0.3f}, {0.02f, 0, 0, 0.02f, 0, 0.02f}, LSLAM_ID_UNKNOWN};
        assert_int_equal(lslam3_observe_points(f, 0, &pt, 1, NULL), LSLAM_OK);
    } else {
        const lslam3_obs_t o = {2.5f, 0.3f, 0.1f, LSLAM_ID_UNKNOWN};
        assert_int_equal(lslam3_observe(f, 0, &o, 1, NULL), LSLAM_OK);
    }
    assert_int_equal(lslam3_control(f, 100000, u), LSLAM_OK);
    if (frozen) {
        assert_int_equal(lslam3_observe_points(f, 100000, NULL, 0, NULL), LSLAM_OK);
        assert_int_equal(lslam3_control(f, 200000, u), LSLAM_OK);
    }
    assert_int_equal(f->particle[0].n_lm, 1);
    const int dense = kind == LSLAM_FILTER_LSLAM || kind == LSLAM_FILTER_LSLAM_EXACT;
    assert_int_equal(f->particle[0].n_active, dense && !frozen ? 1 : 0);
    return f;
}

static void lslam_state(lslam3_filter_t *f, int frozen, double R[9], double x[3], double m[3], double Pp[9],
                        double Pt[9], double Cpt[9], double Se[9], double Ce[9])
{
    lslam3_particle_t *pt = &f->particle[0];
    rand_rotation(R);
    double dist = 0;
    while (dist < 1.5) {
        for (int c = 0; c < 3; c++) {
            x[c] = 5.0 * d_gauss(&g_rng);
            m[c] = x[c] + 3.0 * d_gauss(&g_rng);
        }
        dist = sqrt((m[0] - x[0]) * (m[0] - x[0]) + (m[1] - x[1]) * (m[1] - x[1]) + (m[2] - x[2]) * (m[2] - x[2]));
    }
    /* (theta, a) and (b, eta) independent, p = a + b: Cov(theta, eta) = 0 as the filter has it */
    double Ta[36], Be[36];
    rand_spd(6, 0.2, Ta);
    rand_spd(6, 0.15, Be);
    const double ks = 0.03 / 0.15; /* eta's scale: rotation deviations of ~0.03 rad */
    for (int c = 0; c < 3; c++) {
        for (int d = 0; d < 3; d++) {
            Pt[3 * c + d] = Ta[6 * c + d];
            Cpt[3 * c + d] = frozen ? 0.0 : Ta[6 * (3 + c) + d]; /* Cov(p_c, theta_d) */
            Pp[3 * c + d] = Ta[6 * (3 + c) + 3 + d] + Be[6 * c + d];
            Ce[3 * c + d] = ks * Be[6 * c + 3 + d];
            Se[3 * c + d] = ks * ks * Be[6 * (3 + c) + 3 + d];
        }
    }
    for (int i = 0; i < 9; i++) pt->R[i] = (float)R[i];
    for (int c = 0; c < 3; c++) {
        pt->x[c] = (float)x[c];
        for (int d = c; d < 3; d++) {
            pt->P[packed_index(LSLAM3_DENSE_DIM, (size_t)c, (size_t)d)] = (float)Pp[3 * c + d];
            pt->Seta[sym(c, d)] = (float)Se[3 * c + d];
        }
        for (int d = 0; d < 3; d++) pt->Cpe[3 * c + d] = (float)Ce[3 * c + d];
    }
    if (frozen) {
        lslam3_landmark_t *lm = &pt->lm[0];
        for (int c = 0; c < 3; c++) {
            lm->m[c] = (float)m[c];
            for (int d = c; d < 3; d++) {
                lm->P[sym(c, d)] = (float)Pt[3 * c + d];
                lm->Pdep[sym(c, d)] = 0.0f;
            }
        }
    } else {
        for (int c = 0; c < 3; c++) {
            pt->x[3 + c] = (float)m[c];
            for (int d = 0; d < 3; d++) {
                if (c <= d) pt->P[packed_index(LSLAM3_DENSE_DIM, 3u + (size_t)c, 3u + (size_t)d)] = (float)Pt[3 * c + d];
                pt->P[packed_index(LSLAM3_DENSE_DIM, (size_t)c, 3u + (size_t)d)] = (float)Cpt[3 * c + d];
            }
        }
    }
    /* the float state is what the filter reads: the reference starts from it too */
    for (int i = 0; i < 9; i++) R[i] = (double)pt->R[i];
    for (int c = 0; c < 3; c++) {
        x[c] = (double)pt->x[c];
        m[c] = frozen ? (double)pt->lm[0].m[c] : (double)pt->x[3 + c];
        for (int d = 0; d < 3; d++) {
            Pp[3 * c + d] = (double)pt->P[packed_index(LSLAM3_DENSE_DIM, (size_t)c, (size_t)d)];
            Pt[3 * c + d] = frozen ? (double)pt->lm[0].P[sym(c, d)]
                                   : (double)pt->P[packed_index(LSLAM3_DENSE_DIM, 3u + (size_t)c, 3u + (size_t)d)];
            Cpt[3 * c + d] = frozen ? 0.0 : (double)pt->P[packed_index(LSLAM3_DENSE_DIM, (size_t)c, 3u + (size_t)d)];
            Se[3 * c + d] = (double)pt->Seta[sym(c, d)];
            Ce[3 * c + d] = (double)pt->Cpe[3 * c + d];
        }
    }
}

/* S of the world-frame innovation z - (theta - p), z = R exp([eta]x) zb ~ z0 - J eta */
static void lslam_S(const double R[9], const double zb[3], const double Qb[9], const double Pp[9], const double Pt[9],
                    const double Cpt[9], const double Se[9], const double Ce[9], double S[9])
{
    double z[3];
    for (int c = 0; c < 3; c++) z[c] = R[3 * c] * zb[0] + R[3 * c + 1] * zb[1] + R[3 * c + 2] * zb[2];
    const double K[9] = {0, -z[2], z[1], z[2], 0, -z[0], -z[1], z[0], 0};
    double J[9];
    for (int c = 0; c < 3; c++)
        for (int d = 0; d < 3; d++) J[3 * c + d] = K[3 * c] * R[d] + K[3 * c + 1] * R[3 + d] + K[3 * c + 2] * R[6 + d];
    for (int c = 0; c < 3; c++) {
        for (int d = 0; d < 3; d++) {
            double qw = 0, jsj = 0, cj = 0, jc = 0;
            for (int a = 0; a < 3; a++) {
                cj += Ce[3 * c + a] * J[3 * d + a];
                jc += J[3 * c + a] * Ce[3 * d + a];
                for (int b = 0; b < 3; b++) {
                    qw += R[3 * c + a] * Qb[3 * a + b] * R[3 * d + b];
                    jsj += J[3 * c + a] * Se[3 * a + b] * J[3 * d + b];
                }
            }
            S[3 * c + d] = Pt[3 * c + d] - Cpt[3 * d + c] - Cpt[3 * c + d] + Pp[3 * c + d] + qw + jsj - cj - jc;
        }
    }
}

static void lslam_distances_hold_over_random_states(void **state)
{
    (void)state;
    g_rng = 0x9e3779b97f4a7c15ull; /* each test its own stream */
    for (int frozen = 0; frozen <= 1; frozen++) {
        judge_t j = {0};
        double asym = 0;
        for (int draw = 0; draw < DRAWS; draw++) {
            lslam3_filter_t *f = one_landmark(LSLAM_FILTER_LSLAM, frozen, 1);
            double R[9], x[3], m[3], Pp[9], Pt[9], Cpt[9], Se[9], Ce[9];
            lslam_state(f, frozen, R, x, m, Pp, Pt, Cpt, Se, Ce);
            for (int c = 0; c < 3; c++)
                for (int d = 0; d < 3; d++) asym = fmax(asym, fabs(Ce[3 * c + d] - Ce[3 * d + c]) / sqrt(Se[0] * Pp[0]));
            /* the sighting: its noise random, the point where the chosen innovation puts it */
            double Qb[9], dz[3], zb[3], S[9], y[3];
            rand_spd(3, 0.1, Qb);
            for (int c = 0; c < 3; c++) dz[c] = m[c] - x[c];
            for (int c = 0; c < 3; c++) zb[c] = R[c] * dz[0] + R[3 + c] * dz[1] + R[6 + c] * dz[2];
            lslam_S(R, zb, Qb, Pp, Pt, Cpt, Se, Ce, S); /* (the Jacobian at the mean: a first-order S) */
            innovation_at(S, y);
            for (int c = 0; c < 3; c++) zb[c] = R[c] * (dz[0] + y[0]) + R[3 + c] * (dz[1] + y[1]) + R[6 + c] * (dz[2] + y[2]);
            lslam3_point_t pt;
            for (int c = 0; c < 3; c++) {
                pt.z[c] = (float)zb[c];
                for (int d = c; d < 3; d++) pt.Q[sym(c, d)] = (float)Qb[3 * c + d];
            }
            pt.id = LSLAM_ID_UNKNOWN;
            for (int c = 0; c < 3; c++)
                for (int d = 0; d < 3; d++) Qb[3 * c + d] = (double)pt.Q[sym(c, d)];
            for (int c = 0; c < 3; c++) zb[c] = (double)pt.z[c];
            /* the reference at the point as the filter has it */
            lslam_S(R, zb, Qb, Pp, Pt, Cpt, Se, Ce, S);
            double z[3];
            for (int c = 0; c < 3; c++) {
                z[c] = R[3 * c] * zb[0] + R[3 * c + 1] * zb[1] + R[3 * c + 2] * zb[2];
                y[c] = z[c] - (m[c] - x[c]);
            }
            double d2, ll;
            gauss_eval(S, y, &d2, &ll);
            assert_int_equal(lslam3_observe_points(f, frozen ? 200000 : 100000, &pt, 1, NULL), LSLAM_OK);
            judge(&j, f, d2, ll);
            free(f);
        }
        judge_done(&j, frozen ? "lslam, frozen landmark" : "lslam, active landmark");
        assert_true(asym > 0.1); /* Cov(p, eta) asymmetric: a transposition shows */
    }
}

/* ---- FastSLAM 1.0 / 2.0 ------------------------------------------------------------------------- */

/* the measurement of landmark m from pose (p, R exp([w]x)): the body-frame point, or range,
 * azimuth, elevation */
static void h_of(const double p[3], const double R[9], const double w[3], const double m[3], int points, double h[3])
{
    double Rw[9];
    d3_turn(R, w, Rw);
    double q[3];
    for (int c = 0; c < 3; c++) q[c] = Rw[c] * (m[0] - p[0]) + Rw[3 + c] * (m[1] - p[1]) + Rw[6 + c] * (m[2] - p[2]);
    if (points) {
        memcpy(h, q, sizeof(q));
    } else {
        h[0] = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
        h[1] = atan2(q[1], q[0]);
        h[2] = atan2(q[2], hypot(q[0], q[1]));
    }
}

static double wrap(double a)
{
    while (a > M_PI) a -= 2 * M_PI;
    while (a <= -M_PI) a += 2 * M_PI;
    return a;
}

/* Jx = d h / d [p, w] and Jm = d h / d m by central differences */
static void h_jacobians(const double p[3], const double R[9], const double m[3], int points, double Jx[18], double Jm[9])
{
    const double e = 1e-6;
    for (int i = 0; i < 9; i++) {
        double pp[3], pm[3], wp[3] = {0, 0, 0}, wm[3] = {0, 0, 0}, mp[3], mm[3];
        memcpy(pp, p, sizeof(pp));
        memcpy(pm, p, sizeof(pm));
        memcpy(mp, m, sizeof(mp));
        memcpy(mm, m, sizeof(mm));
        if (i < 3) {
            pp[i] += e;
            pm[i] -= e;
        } else if (i < 6) {
            wp[i - 3] = e;
            wm[i - 3] = -e;
        } else {
            mp[i - 6] += e;
            mm[i - 6] -= e;
        }
        double hp[3], hm[3];
        h_of(pp, R, wp, mp, points, hp);
        h_of(pm, R, wm, mm, points, hm);
        for (int r = 0; r < 3; r++) {
            const double v = (r == 1 && !points ? wrap(hp[r] - hm[r]) : hp[r] - hm[r]) / (2 * e);
            if (i < 6) Jx[6 * r + i] = v;
            else Jm[3 * r + i - 6] = v;
        }
    }
}

static void fastslam_distances_hold_over_random_states(void **state)
{
    (void)state;
    g_rng = 0x2545f4914f6cdd1dull;
    for (int two = 0; two <= 1; two++) {
        for (int points = 0; points <= 1; points++) {
            judge_t j = {0};
            double asym = 0;
            for (int draw = 0; draw < DRAWS; draw++) {
                lslam3_filter_t *f = one_landmark(two ? LSLAM_FILTER_FASTSLAM2 : LSLAM_FILTER_FASTSLAM1, 0, points);
                lslam3_particle_t *pt = &f->particle[0];
                double R[9], p[3], m[3], Pm[9], Sg[36], Rn[9];
                rand_rotation(R);
                double dist = 0;
                while (dist < 1.5) { /* a landmark the sensor can range (well off the pose) */
                    for (int c = 0; c < 3; c++) {
                        p[c] = 5.0 * d_gauss(&g_rng);
                        m[c] = p[c] + 3.0 * d_gauss(&g_rng);
                    }
                    dist = sqrt((m[0] - p[0]) * (m[0] - p[0]) + (m[1] - p[1]) * (m[1] - p[1]) + (m[2] - p[2]) * (m[2] - p[2]));
                }
                rand_spd(3, 0.2, Pm);
                rand_spd(6, 0.15, Sg);
                for (int r = 0; r < 6; r++)
                    for (int c = 0; c < 6; c++) Sg[6 * r + c] *= (r < 3 ? 1.0 : 0.2) * (c < 3 ? 1.0 : 0.2);
                for (int i = 0; i < 9; i++) pt->R[i] = (float)R[i];
                for (int c = 0; c < 3; c++) {
                    pt->x[c] = (float)p[c];
                    pt->lm[0].m[c] = (float)m[c];
                    for (int d = c; d < 3; d++) pt->lm[0].P[sym(c, d)] = (float)Pm[3 * c + d];
                }
                for (int i = 0; i < 36; i++) pt->P[i] = two ? (float)Sg[i] : 0.0f;
                for (int i = 0; i < 9; i++) R[i] = (double)pt->R[i];
                for (int c = 0; c < 3; c++) {
                    p[c] = (double)pt->x[c];
                    m[c] = (double)pt->lm[0].m[c];
                    for (int d = 0; d < 3; d++) Pm[3 * c + d] = (double)pt->lm[0].P[sym(c, d)];
                }
                for (int i = 0; i < 36; i++) Sg[i] = (double)pt->P[i];
                for (int r = 0; r < 3; r++)
                    for (int c = 0; c < 3; c++)
                        asym = fmax(asym, fabs(Sg[6 * r + 3 + c] - Sg[6 * c + 3 + r]) / sqrt(Sg[0] * Sg[21]));
                /* the sensor's noise, and the innovation at a chosen distance in its space */
                lslam3_point_t pnt;
                lslam3_obs_t sph;
                if (points) {
                    rand_spd(3, 0.1, Rn);
                    for (int c = 0; c < 3; c++)
                        for (int d = c; d < 3; d++) pnt.Q[sym(c, d)] = (float)Rn[3 * c + d];
                    for (int c = 0; c < 3; c++)
                        for (int d = 0; d < 3; d++) Rn[3 * c + d] = (double)pnt.Q[sym(c, d)];
                } else {
                    const double s[3] = {(double)f->prm.sigma_range_m, (double)f->prm.sigma_az_rad, (double)f->prm.sigma_el_rad};
                    memset(Rn, 0, sizeof(Rn));
                    for (int c = 0; c < 3; c++) Rn[4 * c] = (double)((float)s[c] * (float)s[c]);
                }
                double Jx[18], Jm[9], S[9], h0[3], y[3];
                const double w0[3] = {0, 0, 0};
                h_of(p, R, w0, m, points, h0);
                h_jacobians(p, R, m, points, Jx, Jm);
                for (int r = 0; r < 3; r++) {
                    for (int c = 0; c < 3; c++) {
                        double v = Rn[3 * r + c];
                        for (int a = 0; a < 3; a++)
                            for (int b = 0; b < 3; b++) v += Jm[3 * r + a] * Pm[3 * a + b] * Jm[3 * c + b];
                        for (int a = 0; a < 6; a++)
                            for (int b = 0; b < 6; b++) v += Jx[6 * r + a] * Sg[6 * a + b] * Jx[6 * c + b];
                        S[3 * r + c] = v;
                    }
                }
                do { /* a measurement in the sensor's domain: a positive range, |elevation| < pi/2 */
                    innovation_at(S, y);
                } while (!points && (h0[0] + y[0] < 0.2 || fabs(h0[2] + y[2]) > 1.5));
                if (points) {
                    for (int c = 0; c < 3; c++) pnt.z[c] = (float)(h0[c] + y[c]);
                    pnt.id = LSLAM_ID_UNKNOWN;
                    for (int c = 0; c < 3; c++) y[c] = (double)pnt.z[c] - h0[c];
                } else {
                    sph.range_m = (float)(h0[0] + y[0]);
                    sph.az_rad = (float)wrap(h0[1] + y[1]);
                    sph.el_rad = (float)(h0[2] + y[2]);
                    sph.id = LSLAM_ID_UNKNOWN;
                    y[0] = (double)sph.range_m - h0[0];
                    y[1] = wrap((double)sph.az_rad - h0[1]);
                    y[2] = (double)sph.el_rad - h0[2];
                }
                double d2, ll;
                gauss_eval(S, y, &d2, &ll);
                if (points) {
                    assert_int_equal(lslam3_observe_points(f, 100000, &pnt, 1, NULL), LSLAM_OK);
                } else {
                    assert_int_equal(lslam3_observe(f, 100000, &sph, 1, NULL), LSLAM_OK);
                }
                judge(&j, f, d2, ll);
                free(f);
            }
            char what[64];
            snprintf(what, sizeof(what), "fastslam%d, %s", two ? 2 : 1, points ? "points" : "range-azimuth-elevation");
            judge_done(&j, what);
            if (two) assert_true(asym > 0.1); /* the pose Gaussian's cross block asymmetric */
        }
    }
}

/* ---- moved from test_filter3 ---------------------------------------------------------------- */

/* the association's Mahalanobis distance and log-likelihood under the rotation proposal, against
 * a double-precision reference built from the particle's own prior: z = theta - p + J eta with
 * J = [z]x R, so S = P_tt - P_tp - P_pt + P_pp + Q + J Seta J^T - Cpe J^T - J Cpe^T, where Cpe =
 * Cov(p, eta) is asymmetric after a turning drive; unknown association (the gated candidate), and
 * a frozen landmark (S = P_l + P_pp + Q + the deviation's part) */
static void the_association_distance_is_the_joint_gaussians(void **state)
{
    (void)state;
    for (int frozen = 0; frozen <= 1; frozen++) {
        lslam3_filter_t *f = new_filter3();
        lslam3_params_t prm;
        lslam3_params_default(&prm);
        prm.kind = LSLAM_FILTER_LSLAM;
        prm.motion = LSLAM3_MOTION_RIGID;
        prm.n_particles = 1;
        prm.rotation_proposal = 1;
        prm.sampled_association = 0;
        prm.gate_chi2 = 50.0f;
        prm.new_chi2 = 50.0f;
        prm.active_window = (uint16_t)(frozen ? 1 : 0); /* frozen at the end of its first scan */
        for (int c = 0; c < 3; c++) prm.sigma_w_rps[c] = 0.05f + 0.02f * (float)c;
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
        const float u[6] = {1.0f, 0.3f, -0.2f, 0.2f, -0.3f, 0.4f};
        lslam3_point_t pt = {{2.0f, 0.7f, -0.4f}, {0.02f, 0.005f, -0.003f, 0.03f, 0.004f, 0.015f}, LSLAM_ID_UNKNOWN};
        assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
        assert_int_equal(lslam3_observe_points(f, 0, &pt, 1, NULL), LSLAM_OK); /* one landmark */
        for (int k = 1; k <= 5; k++) {
            assert_int_equal(lslam3_control(f, (int64_t)k * 100000, u), LSLAM_OK);
        }
        if (frozen) {
            assert_int_equal(lslam3_observe_points(f, 500000, NULL, 0, NULL), LSLAM_OK); /* frozen now */
            for (int k = 6; k <= 10; k++) {
                assert_int_equal(lslam3_control(f, (int64_t)k * 100000, u), LSLAM_OK);
            }
        }
        const lslam3_particle_t *P0 = &f->particle[0];
        assert_int_equal(P0->n_lm, 1);
        assert_int_equal(P0->n_active, frozen ? 0 : 1);
        /* the prior: the second sighting at the particle's mean pose, slightly off */
        double R[9], x[3], m[3], Pp[3][3], Pt[3][3], Cpt[3][3], Se[3][3], Ce[3][3];
        for (int i = 0; i < 9; i++) R[i] = P0->R[i];
        for (int c = 0; c < 3; c++) x[c] = P0->x[c];
        for (int c = 0; c < 3; c++) {
            for (int d = 0; d < 3; d++) {
                const int a = c < d ? c : d, b = c < d ? d : c;
                Pp[c][d] = P0->P[a * LSLAM3_DENSE_DIM - a * (a - 1) / 2 + (b - a)];
                Se[c][d] = P0->Seta[a == 0 ? b : a + b + 1];
                Ce[c][d] = P0->Cpe[3 * c + d];
                if (frozen) {
                    Pt[c][d] = P0->lm[0].P[a == 0 ? b : a + b + 1];
                    Cpt[c][d] = 0.0;
                    m[c] = P0->lm[0].m[c];
                } else {
                    const int ia = 3 + a, ib = 3 + b;
                    Pt[c][d] = P0->P[ia * LSLAM3_DENSE_DIM - ia * (ia - 1) / 2 + (ib - ia)];
                    const int r = c, q = 3 + d; /* Cov(p_c, theta_d), r < q */
                    Cpt[c][d] = P0->P[r * LSLAM3_DENSE_DIM - r * (r - 1) / 2 + (q - r)];
                    m[c] = P0->x[3 + c];
                }
            }
        }
        double zb[3] = {0.3, 0.1, -0.05};
        /* the body-frame point the filter will see: R^T (m - x) and a little off */
        for (int c = 0; c < 3; c++) {
            double v = 0;
            for (int q = 0; q < 3; q++) v += R[3 * q + c] * (m[q] - x[q]);
            zb[c] += v;
            pt.z[c] = (float)zb[c];
        }
        double z[3], Qw[3][3], Qb[3][3], J[3][3];
        for (int c = 0; c < 3; c++) {
            z[c] = 0;
            for (int q = 0; q < 3; q++) z[c] += R[3 * c + q] * (double)pt.z[q];
        }
        for (int c = 0; c < 3; c++) {
            for (int d = 0; d < 3; d++) {
                const int a = c < d ? c : d, b = c < d ? d : c;
                Qb[c][d] = pt.Q[a == 0 ? b : a + b + 1];
            }
        }
        for (int c = 0; c < 3; c++) {
            for (int d = 0; d < 3; d++) {
                double v = 0;
                for (int a = 0; a < 3; a++)
                    for (int b = 0; b < 3; b++) v += R[3 * c + a] * Qb[a][b] * R[3 * d + b];
                Qw[c][d] = v;
            }
        }
        const double K[3][3] = {{0, -z[2], z[1]}, {z[2], 0, -z[0]}, {-z[1], z[0], 0}};
        for (int c = 0; c < 3; c++) {
            for (int d = 0; d < 3; d++) {
                J[c][d] = K[c][0] * R[d] + K[c][1] * R[3 + d] + K[c][2] * R[6 + d];
            }
        }
        double S[3][3], y[3];
        for (int c = 0; c < 3; c++) {
            y[c] = z[c] - (m[c] - x[c]);
            for (int d = 0; d < 3; d++) {
                double jsj = 0, cj = 0, jc = 0;
                for (int a = 0; a < 3; a++) {
                    cj += Ce[c][a] * J[d][a];
                    jc += J[c][a] * Ce[d][a];
                    for (int b = 0; b < 3; b++) jsj += J[c][a] * Se[a][b] * J[d][b];
                }
                S[c][d] = Pt[c][d] - Cpt[d][c] - Cpt[c][d] + Pp[c][d] + Qw[c][d] + jsj - cj - jc;
            }
        }
        const double det = S[0][0] * (S[1][1] * S[2][2] - S[1][2] * S[2][1]) - S[0][1] * (S[1][0] * S[2][2] - S[1][2] * S[2][0]) +
                           S[0][2] * (S[1][0] * S[2][1] - S[1][1] * S[2][0]);
        double I[3][3];
        for (int c = 0; c < 3; c++) {
            for (int d = 0; d < 3; d++) {
                const int c1 = (d + 1) % 3, c2 = (d + 2) % 3, r1 = (c + 1) % 3, r2 = (c + 2) % 3;
                I[c][d] = (S[c1][r1] * S[c2][r2] - S[c1][r2] * S[c2][r1]) / det;
            }
        }
        double d2 = 0;
        for (int c = 0; c < 3; c++)
            for (int d = 0; d < 3; d++) d2 += y[c] * I[c][d] * y[d];
        const double ll = -0.5 * (d2 + log(det) + 3.0 * log(6.283185307179586));
        double asym = 0;
        for (int c = 0; c < 3; c++)
            for (int d = 0; d < 3; d++) asym = fmax(asym, fabs(Ce[c][d] - Ce[d][c]));
        assert_true(asym > 1e-4); /* Cpe is asymmetric: a transposition would show */
        const int64_t t = frozen ? 1000000 : 500000;
        assert_int_equal(lslam3_observe_points(f, t, &pt, 1, NULL), LSLAM_OK);
        assert_true(f->as.n_pair >= 1);
        print_message("  %s landmark: d2 %.5f (reference %.5f), ll %.5f (reference %.5f)\n", frozen ? "frozen" : "active",
                      (double)f->as.pair[0].d2, d2, (double)f->as.pair[0].ll, ll);
        assert_true(fabs((double)f->as.pair[0].d2 - d2) < 2e-4 * d2 + 1e-5);
        assert_true(fabs((double)f->as.pair[0].ll - ll) < 2e-4 * fabs(ll) + 2e-4);
        free(f);
    }
}

/* the particles choosing landmark A among the 100 after a scan of one point between two
 * landmarks A and B 1 m apart, the robot's position uncertain by about 0.5 m along their line
 * (both within the gate of every particle); seeds 1..10. mode 0: A and B in the dense filter,
 * mapped from the known start; 1: the same frozen (independent of the robot); 2: mapped a
 * quarter second into the drive (correlated with the robot), then frozen */
static int choosing_a(uint8_t sampled, uint8_t known, int mode, double *sd_y)
{
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.n_particles = 100;
    prm.known_association = known;
    prm.sampled_association = sampled;
    prm.rotation_proposal = 0;
    prm.resample_ess_frac = 0.0f;
    prm.sigma_v_mps[0] = prm.sigma_v_mps[2] = 0.01f;
    prm.sigma_v_mps[1] = 0.5f;
    prm.sigma_w_rps[0] = prm.sigma_w_rps[1] = prm.sigma_w_rps[2] = 0.0f;
    prm.active_window = mode != 0 ? 1u : 0u;
    const float u[6] = {0, 0, 0, 0, 0, 0};
    const int64_t t_map = mode == 2 ? 250000 : 0;
    int a = 0;
    for (int seed = 1; seed <= 10; seed++) {
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, (uint64_t)seed), LSLAM_OK);
        assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
        assert_int_equal(lslam3_control(f, t_map, u), LSLAM_OK);
        lslam3_point_t lm[2] = {{{2.0f, 0.5f, 0.0f}, {1e-3f, 0, 0, 1e-3f, 0, 1e-3f}, 1u},
                                {{2.0f, -0.5f, 0.0f}, {1e-3f, 0, 0, 1e-3f, 0, 1e-3f}, 2u}};
        assert_int_equal(lslam3_observe_points(f, t_map, lm, 2, NULL), LSLAM_OK);
        if (mode != 0) {
            /* a scan of somewhere else: A and B, unseen for one, are frozen after it */
            lslam3_point_t far = {{-3.0f, 5.0f, 1.0f}, {1e-3f, 0, 0, 1e-3f, 0, 1e-3f}, 3u};
            assert_int_equal(lslam3_control(f, 500000, u), LSLAM_OK);
            assert_int_equal(lslam3_observe_points(f, 500000, &far, 1, NULL), LSLAM_OK);
            assert_int_equal(lslam3_active_count(f, 0), 1);
        }
        assert_int_equal(lslam3_control(f, 1000000, u), LSLAM_OK);
        float P[6];
        assert_int_equal(lslam3_particle_pose(f, 0, NULL, P, NULL), LSLAM_OK);
        *sd_y = sqrt((double)P[3]);
        /* seen 0.4 m from A, 0.6 m from B; marker B's id */
        lslam3_point_t z = {{2.0f, 0.1f, 0.0f}, {1e-3f, 0, 0, 1e-3f, 0, 1e-3f}, 2u};
        assert_int_equal(lslam3_observe_points(f, 1000000, &z, 1, NULL), LSLAM_OK);
        assert_int_equal(lslam3_counters(f)->updates, 100);
        for (uint16_t i = 0; i < prm.n_particles; i++) {
            /* A and B are the particle's first two landmarks; the one seen in the last scan */
            const lslam3_landmark_t *l = f->particle[i].lm;
            assert_true(l[0].last_seen != l[1].last_seen);
            const int took_a = l[0].last_seen > l[1].last_seen;
            if (mode != 2) {
                /* from the known start: matched to A the robot moves to +0.4, to B to -0.6 */
                float p[3];
                assert_int_equal(lslam3_particle_pose(f, i, p, NULL, NULL), LSLAM_OK);
                assert_true(fabsf(p[1] - k_p0[1] - (took_a ? 0.4f : -0.6f)) < 0.05f);
            }
            a += took_a;
        }
    }
    free(f);
    return a;
}

/* Sampled association: at the mean every particle takes the likelier landmark A; ranked at a
 * position drawn from its filter, a particle takes A exactly when its draw lies on A's side of
 * the midpoint, P(dp_y > -0.1) = Phi(0.1 / sd_y), within 4 binomial sd over 1000 particles,
 * with A and B in the dense filter and frozen from the known start; A and B frozen with their
 * correlation to the robot dropped are ranked at their marginal (A for all); known association
 * is unaffected (marker B for all) */
static void sampled_association_tries_both_landmarks(void **state)
{
    (void)state;
    for (int mode = 0; mode <= 2; mode++) {
        double sd;
        assert_int_equal(choosing_a(0, 0, mode, &sd), 1000);
        const int a = choosing_a(1, 0, mode, &sd);
        ASSERT_SAMPLED_SHARE(a, mode, sd);
        assert_int_equal(choosing_a(1, 1, mode, &sd), 0);
    }
}

/* log N(v; 0, S) in double for a full 3 x 3 S, up to the constant */
static double ll3_d(double S[3][3], const double v[3])
{
    double Si[3][3];
    inv3(S, Si);
    const double det = S[0][0] * (S[1][1] * S[2][2] - S[1][2] * S[2][1]) - S[0][1] * (S[1][0] * S[2][2] - S[1][2] * S[2][0]) +
                       S[0][2] * (S[1][0] * S[2][1] - S[1][1] * S[2][0]);
    double d2 = 0;
    for (int c = 0; c < 3; c++)
        for (int d = 0; d < 3; d++) d2 += v[c] * Si[c][d] * v[d];
    return -0.5 * d2 - 0.5 * log(det);
}

/* as test_filter's oracle, in 6-DoF: from the measurement model z = theta - p + J eta + v alone
 * (theta independent of p, frozen from the known start; (p, eta) jointly Gaussian, Cov(p, eta)
 * = Cpe, Var(eta) = Seta): given p = mean + dp, eta is N(Cpe^T Pi dp, Seta - Cpe^T Pi Cpe) and
 * candidate X's innovation is y + dp - J E[eta | p], its covariance Pl + J Var(eta | p) J^T + Q;
 * the share of M draws dp ~ N(0, Ppp) that rank A above B. cross 1: that; 0: eta taken as
 * independent of p; -1: the correlation with the wrong sign. All packed {xx, xy, xz, yy, yz, zz}
 * but Cpe (row-major, Cpe[3 c + q] = Cov(p_c, eta_q)) and J (row-major) */
static double share_a_given_draws3(const float Ppp[6], const float Cpe[9], const float Seta[6], const float J[9],
                                   const float Q[6], const float Pl[2][6], const double y[2][3], int cross)
{
    double Pp[3][3], Pi[3][3], Se[3][3], C[3][3], Jd[3][3];
    for (int c = 0; c < 3; c++)
        for (int d = 0; d < 3; d++) {
            const int q = c <= d ? (c == 0 ? d : c + d + 1) : (d == 0 ? c : c + d + 1);
            Pp[c][d] = Ppp[q];
            Se[c][d] = Seta[q];
            C[c][d] = Cpe[3 * c + d];
            Jd[c][d] = J[3 * c + d];
        }
    inv3(Pp, Pi);
    double G[3][3]; /* Cpe^T Pi: E[eta | p] = G dp */
    for (int q = 0; q < 3; q++)
        for (int d = 0; d < 3; d++) {
            G[q][d] = 0;
            for (int c = 0; c < 3; c++) G[q][d] += C[c][q] * Pi[c][d];
        }
    double V[3][3]; /* Var(eta | p) */
    for (int q = 0; q < 3; q++)
        for (int t = 0; t < 3; t++) {
            V[q][t] = Se[q][t];
            for (int d = 0; d < 3 && cross != 0; d++) V[q][t] -= G[q][d] * C[d][t];
        }
    double S[2][3][3];
    for (int x = 0; x < 2; x++)
        for (int c = 0; c < 3; c++)
            for (int d = 0; d < 3; d++) {
                const int q = c <= d ? (c == 0 ? d : c + d + 1) : (d == 0 ? c : c + d + 1);
                double v = (double)Pl[x][q] + Q[q];
                for (int a = 0; a < 3; a++)
                    for (int b = 0; b < 3; b++) v += Jd[c][a] * V[a][b] * Jd[d][b];
                S[x][c][d] = v;
            }
    double L[3][3] = {{0}};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j <= i; j++) {
            double v = Pp[i][j];
            for (int k = 0; k < j; k++) v -= L[i][k] * L[j][k];
            L[i][j] = i == j ? sqrt(v) : v / L[j][j];
        }
    lslam_rng_t r;
    lslam_rng_seed(&r, 78);
    enum { M = 100000 };
    int a = 0;
    for (int t = 0; t < M; t++) {
        const double g[3] = {lslam_rng_normal(&r), lslam_rng_normal(&r), lslam_rng_normal(&r)};
        double dp[3], eta[3], v[2][3];
        for (int c = 0; c < 3; c++) dp[c] = L[c][0] * g[0] + L[c][1] * g[1] + L[c][2] * g[2];
        for (int q = 0; q < 3; q++) eta[q] = (double)cross * (G[q][0] * dp[0] + G[q][1] * dp[1] + G[q][2] * dp[2]);
        for (int x = 0; x < 2; x++)
            for (int c = 0; c < 3; c++) v[x][c] = y[x][c] + dp[c] - (Jd[c][0] * eta[0] + Jd[c][1] * eta[1] + Jd[c][2] * eta[2]);
        a += ll3_d(S[0], v[0]) > ll3_d(S[1], v[1]);
    }
    return (double)a / M;
}

/* Sampled association with the rotation proposal: the observation's deviation term J eta is
 * correlated with the drawn position (Cov(J eta, p) = J Cpe^T) and the likelihood given the draw
 * conditions it too (filter3.c eta_given_robot). A and B from the known start, frozen; the body
 * driven 1 s at 3 m/s with a noisy yaw rate (its rotation deviation and the position it moves
 * correlated, along y); then a point seen between them, B the likelier at the mean: ahead (A (12,
 * 0.75, 0), B (12, -0.25, 0), the point (12, 0, 0) from the start) and to the side (A (3.6, 9, 0),
 * B (2.8, 9, 0), the point (3, 9, 0): J's yaw column across the correlation, where a transposed
 * J Cpe^T would differ). The share of 1000 particles (10 seeds, alike before the scan - checked)
 * taking A is the double oracle's - the particle's own Ppp, Cpe, Seta; z = R z_body, Q = R Q_body
 * R^T and J = [z]x R (R_true = R exp([eta]x)) computed here - within 4 binomial sd; the oracles
 * without the correlation and (ahead) with its sign flipped are out of that reach */
static void sampled_association_conditions_the_rotation_deviation(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.n_particles = 100;
    prm.sampled_association = 1;
    prm.rotation_proposal = 1;
    prm.resample_ess_frac = 0.0f;
    prm.sigma_v_mps[0] = prm.sigma_v_mps[1] = prm.sigma_v_mps[2] = 0.02f;
    prm.sigma_w_rps[0] = prm.sigma_w_rps[1] = 0.0f;
    prm.sigma_w_rps[2] = 0.15f;
    prm.active_window = 1u;
    const float u0[6] = {0, 0, 0, 0, 0, 0};
    const float u[6] = {3.0f, 0, 0, 0, 0, 0};
    const float pc[6] = {1e-4f, 0, 0, 1e-4f, 0, 1e-4f};
    for (int side = 0; side <= 1; side++) {
        /* from the start (body = world at the start) */
        const float A[3] = {side ? 3.6f : 12.0f, side ? 9.0f : 0.75f, 0.0f};
        const float B[3] = {side ? 2.8f : 12.0f, side ? 9.0f : -0.25f, 0.0f};
        const float Z[3] = {side ? 3.0f : 12.0f, side ? 9.0f : 0.0f, 0.0f};
        int a = 0;
        double want = 0.0, without = 0.0, flipped = 0.0;
        float Ppp1[6], Cpe1[9];
        for (int seed = 1; seed <= 10; seed++) {
            assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, (uint64_t)seed), LSLAM_OK);
            assert_int_equal(lslam3_control(f, 0, u0), LSLAM_OK);
            lslam3_point_t lm[2] = {{{A[0], A[1], A[2]}, {0}, 1u}, {{B[0], B[1], B[2]}, {0}, 2u}};
            memcpy(lm[0].Q, pc, sizeof(pc));
            memcpy(lm[1].Q, pc, sizeof(pc));
            assert_int_equal(lslam3_observe_points(f, 0, lm, 2, NULL), LSLAM_OK);
            lslam3_point_t far = {{-3.0f, -5.0f, 1.0f}, {0}, 3u}; /* A and B frozen after it */
            memcpy(far.Q, pc, sizeof(pc));
            assert_int_equal(lslam3_observe_points(f, 0, &far, 1, NULL), LSLAM_OK);
            assert_int_equal(f->particle[0].lm[0].slot, LSLAM_NONE);
            assert_int_equal(f->particle[0].lm[1].slot, LSLAM_NONE);
            for (int k = 0; k <= 10; k++) assert_int_equal(lslam3_control(f, 100000 * k, k < 10 ? u : u0), LSLAM_OK);
            const lslam3_particle_t *pt = &f->particle[0];
            float p[3], Ppp[6], R[9];
            assert_int_equal(lslam3_particle_pose(f, 0, p, Ppp, R), LSLAM_OK);
            assert_true(fabsf(p[0] - k_p0[0] - 3.0f) < 1e-3f && fabsf(p[1] - k_p0[1]) < 1e-4f);
            for (uint16_t i = 1; i < prm.n_particles; i++) { /* the particles alike before the scan */
                float Pi_[6];
                assert_int_equal(lslam3_particle_pose(f, i, NULL, Pi_, NULL), LSLAM_OK);
                assert_memory_equal(Pi_, Ppp, sizeof(Ppp));
                assert_memory_equal(f->particle[i].Cpe, pt->Cpe, sizeof(pt->Cpe));
            }
            if (seed == 1) {
                memcpy(Ppp1, Ppp, sizeof(Ppp1));
                memcpy(Cpe1, pt->Cpe, sizeof(Cpe1));
            } else {
                assert_memory_equal(Ppp, Ppp1, sizeof(Ppp));
                assert_memory_equal(pt->Cpe, Cpe1, sizeof(Cpe1));
            }
            /* the point in the mean body frame: R^T (w - p) */
            const float w[3] = {k_p0[0] + Z[0] - p[0], k_p0[1] + Z[1] - p[1], k_p0[2] + Z[2] - p[2]};
            lslam3_point_t z = {{0}, {0}, 4u};
            for (int c = 0; c < 3; c++) z.z[c] = R[c] * w[0] + R[3 + c] * w[1] + R[6 + c] * w[2];
            memcpy(z.Q, pc, sizeof(pc));
            if (seed == 1) {
                /* z = R z_body, Q = R Q_body R^T, J = [z]x R: the measurement model's */
                float zw[3], Qw[6], J[9], Pl[2][6];
                double y[2][3];
                for (int c = 0; c < 3; c++) zw[c] = R[3 * c] * z.z[0] + R[3 * c + 1] * z.z[1] + R[3 * c + 2] * z.z[2];
                for (int c = 0; c < 3; c++)
                    for (int d = c; d < 3; d++) {
                        double v = 0;
                        for (int e = 0; e < 3; e++)
                            for (int g = 0; g < 3; g++) {
                                const int q = e <= g ? (e == 0 ? g : e + g + 1) : (g == 0 ? e : e + g + 1);
                                v += R[3 * c + e] * pc[q] * R[3 * d + g];
                            }
                        Qw[c == 0 ? d : c + d + 1] = (float)v;
                    }
                const float K[9] = {0, -zw[2], zw[1], zw[2], 0, -zw[0], -zw[1], zw[0], 0};
                for (int c = 0; c < 3; c++)
                    for (int d = 0; d < 3; d++)
                        J[3 * c + d] = K[3 * c] * R[d] + K[3 * c + 1] * R[3 + d] + K[3 * c + 2] * R[6 + d];
                for (int x = 0; x < 2; x++) {
                    const lslam3_landmark_t *l = &pt->lm[x];
                    memcpy(Pl[x], l->P, sizeof(Pl[x]));
                    for (int q = 0; q < 6; q++) assert_true(l->Pdep[q] == 0.0f); /* independent */
                    for (int c = 0; c < 3; c++) y[x][c] = (double)zw[c] - ((double)l->m[c] - p[c]);
                }
                want = share_a_given_draws3(Ppp, pt->Cpe, pt->Seta, J, Qw, (const float (*)[6])Pl,
                                            (const double (*)[3])y, 1);
                without = share_a_given_draws3(Ppp, pt->Cpe, pt->Seta, J, Qw, (const float (*)[6])Pl,
                                               (const double (*)[3])y, 0);
                flipped = share_a_given_draws3(Ppp, pt->Cpe, pt->Seta, J, Qw, (const float (*)[6])Pl,
                                               (const double (*)[3])y, -1);
                print_message("  %s: position sd y %.3f m, yaw deviation sd %.4f rad, corr(p_y, eta_z) %.2f\n",
                              side ? "to the side" : "ahead", sqrt(Ppp[3]), sqrt(pt->Seta[5]),
                              pt->Cpe[5] / sqrt(pt->Seta[5] * Ppp[3]));
            }
            assert_int_equal(lslam3_observe_points(f, 1000000, &z, 1, NULL), LSLAM_OK);
            for (uint16_t i = 0; i < prm.n_particles; i++) {
                const lslam3_landmark_t *l = f->particle[i].lm;
                assert_true(l[0].last_seen != l[1].last_seen);
                a += l[0].last_seen > l[1].last_seen;
            }
        }
        ASSERT_ORACLE_SHARE(a, want, without, flipped, !side);
    }
    free(f);
}

/* ---- the pose Gaussian between scans, against a Monte Carlo of the motion itself ------------- */

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(lslam_distances_hold_over_random_states),
        cmocka_unit_test(fastslam_distances_hold_over_random_states),
        cmocka_unit_test(the_association_distance_is_the_joint_gaussians),
        cmocka_unit_test(sampled_association_tries_both_landmarks),
        cmocka_unit_test(sampled_association_conditions_the_rotation_deviation),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
