/* The joint compatibility search (src/assoc.c lslam_assoc_joint, JCBB) and the dense filters'
 * terms of it (src/dense.c, src/dense3.c): the search against an exhaustive enumeration of the
 * same hypotheses in double, its bounds and what it leaves to the greedy resolution, the case it
 * exists for (a shared robot offset that makes the nearest landmark the wrong one), and the
 * covariance of two pairs' innovations against H Sigma H^T computed here from the filters' whole
 * covariance, the heading (rotation) deviation included. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "assoc_core.h"
#include "helpers.h"
#include "internal.h"
#include "internal3.h"
#include "helpers3.h"

/* ---- a synthetic problem: the state x = [p (2), theta_1 .. theta_L (2 each)], Sigma SPD, the
 * innovation of (k, l): y = z_k - (theta_l - p), its covariance H1 Sigma H2^T (+ R_k for a pair
 * with itself) --------------------------------------------------------------------------- */
#define PL 6                /* landmarks */
#define PN (2 + 2 * PL)     /* state */
#define PK 6                /* observations */

typedef struct {
    double Sig[PN][PN];
    double x[PN];
    double z[PK][2];
    double R[PK][3];
} problem_t;

static double unif(uint64_t *s)
{
    *s = *s * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(*s >> 11) / 9007199254740992.0;
}

static void p_innov(const problem_t *P, uint16_t k, uint16_t l, double y[2])
{
    for (int c = 0; c < 2; c++) {
        y[c] = P->z[k][c] - (P->x[2 + 2 * l + c] - P->x[c]);
    }
}

/* Cov(y_(k1,l1), y_(k2,l2)) from H = [+I at p, -I at theta_l] */
static void p_cov(const problem_t *P, uint16_t k1, uint16_t l1, uint16_t k2, uint16_t l2, double C[4])
{
    double H1[2][PN] = {{0}}, H2[2][PN] = {{0}};
    for (int c = 0; c < 2; c++) {
        H1[c][c] = 1.0;
        H1[c][2 + 2 * l1 + c] = -1.0;
        H2[c][c] = 1.0;
        H2[c][2 + 2 * l2 + c] = -1.0;
    }
    for (int a = 0; a < 2; a++) {
        for (int b = 0; b < 2; b++) {
            double v = 0.0;
            for (int i = 0; i < PN; i++) {
                for (int j = 0; j < PN; j++) {
                    v += H1[a][i] * P->Sig[i][j] * H2[b][j];
                }
            }
            if (k1 == k2 && l1 == l2) {
                v += P->R[k1][a == b ? 2 * a : 1];
            }
            C[2 * a + b] = v;
        }
    }
}

static void cb_innov(void *ctx, uint16_t k, uint16_t l, float *y)
{
    double d[2];
    p_innov(ctx, k, l, d);
    y[0] = (float)d[0];
    y[1] = (float)d[1];
}

static void cb_cov(void *ctx, uint16_t k1, uint16_t l1, uint16_t k2, uint16_t l2, float *C)
{
    double d[4];
    p_cov(ctx, k1, l1, k2, l2, d);
    for (int q = 0; q < 4; q++) {
        C[q] = (float)d[q];
    }
}

#define NMAX (2 * PK)

/* y^T S^-1 y for the N x N system A = [S | y] (rows of NMAX + 1), in double: Gauss-Jordan with
 * partial pivoting; A is overwritten */
static double nis_of(double A[][NMAX + 1], int N)
{
    double ys[NMAX];
    for (int r = 0; r < N; r++) {
        ys[r] = A[r][N];
    }
    for (int c = 0; c < N; c++) {
        int piv = c;
        for (int r = c + 1; r < N; r++) {
            if (fabs(A[r][c]) > fabs(A[piv][c])) piv = r;
        }
        for (int q = 0; q <= N; q++) {
            const double t = A[c][q];
            A[c][q] = A[piv][q];
            A[piv][q] = t;
        }
        for (int r = 0; r < N; r++) {
            if (r == c) continue;
            const double m = A[r][c] / A[c][c];
            for (int q = c; q <= N; q++) A[r][q] -= m * A[c][q];
        }
    }
    double nis = 0.0;
    for (int r = 0; r < N; r++) {
        nis += ys[r] * A[r][N] / A[r][r];
    }
    return nis;
}

/* the joint NIS of pairs (ks[i], ls[i]), i < n, in double */
static double joint_nis(const problem_t *P, const uint16_t *ks, const uint16_t *ls, int n)
{
    double A[NMAX][NMAX + 1];
    const int N = 2 * n;
    for (int i = 0; i < n; i++) {
        double y[2];
        p_innov(P, ks[i], ls[i], y);
        for (int j = 0; j < n; j++) {
            double C[4];
            p_cov(P, ks[i], ls[i], ks[j], ls[j], C);
            for (int a = 0; a < 2; a++) {
                for (int b = 0; b < 2; b++) {
                    A[2 * i + a][2 * j + b] = C[2 * a + b];
                }
            }
        }
        A[2 * i][N] = y[0];
        A[2 * i + 1][N] = y[1];
    }
    return nis_of(A, N);
}

/* the chi2 threshold the search uses, in double (Wilson-Hilferty at the gate's quantile) */
static double thr_d(double z, int dof)
{
    const double c = 2.0 / (9.0 * dof);
    const double t = 1.0 - c + z * sqrt(c);
    return dof * t * t * t;
}

typedef struct {
    const problem_t *P;
    const lslam_assoc_t *a;
    int m;
    double z;
    int best;
    int choice[PK];      /* the current path: pair index per level, -1 none */
    int best_choice[PK]; /* the first hypothesis of the most pairings */
    int borderline;      /* a prefix's NIS within 0.1 % of its threshold (float may decide otherwise) */
} enum_t;

/* every hypothesis in the search's order (each level's candidates by d2, then none), a
 * hypothesis taken only while each prefix passes its joint threshold; the first of the most
 * pairings is the search's answer */
static void enumerate(enum_t *e, int j, uint16_t *ks, uint16_t *ls, int s)
{
    if (j == e->m) {
        if (s > e->best) {
            e->best = s;
            memcpy(e->best_choice, e->choice, sizeof(e->choice));
        }
        return;
    }
    const uint16_t k = (uint16_t)j;
    for (uint16_t i = 0; i < e->a->n_pair; i++) {
        const lslam_pair_t *p = &e->a->pair[i];
        if (p->obs != k) continue;
        int used = 0;
        for (int q = 0; q < s; q++) used |= ls[q] == p->lm;
        if (used) continue;
        ks[s] = k;
        ls[s] = p->lm;
        const double nis = joint_nis(e->P, ks, ls, s + 1);
        const double thr = thr_d(e->z, 2 * (s + 1));
        if (fabs(nis - thr) < 1e-3 * thr) e->borderline = 1;
        if (nis < thr) {
            e->choice[j] = i;
            enumerate(e, j + 1, ks, ls, s + 1);
        }
    }
    e->choice[j] = -1;
    enumerate(e, j + 1, ks, ls, s);
}

/* a random problem: every observation with 2-3 candidates among PL landmarks (all ambiguous, so
 * the search's order is the observations'), pushed in order of d2 as the association does */
static void random_problem(problem_t *P, lslam_assoc_t *a, uint64_t *s, int m)
{
    double A[PN][PN];
    for (int i = 0; i < PN; i++)
        for (int j = 0; j < PN; j++) A[i][j] = unif(s) - 0.5;
    for (int i = 0; i < PN; i++) {
        for (int j = 0; j < PN; j++) {
            double v = i == j ? 0.05 : 0.0;
            for (int q = 0; q < PN; q++) v += 0.3 * A[i][q] * A[j][q];
            P->Sig[i][j] = v;
        }
        P->x[i] = 4.0 * unif(s) - 2.0;
    }
    lslam_assoc_begin(a);
    for (int k = 0; k < m; k++) {
        P->z[k][0] = 4.0 * unif(s) - 2.0;
        P->z[k][1] = 4.0 * unif(s) - 2.0;
        P->R[k][0] = 0.05 + 0.1 * unif(s);
        P->R[k][1] = 0.02 * (unif(s) - 0.5);
        P->R[k][2] = 0.05 + 0.1 * unif(s);
        lslam_assoc_obs_begin(a, (uint16_t)k, 0, 0);
        const int c = 2 + (unif(s) < 0.5);
        uint16_t ls[3];
        for (int q = 0; q < c; q++) {
            int dup;
            do {
                ls[q] = (uint16_t)(unif(s) * PL);
                dup = 0;
                for (int r = 0; r < q; r++) dup |= ls[r] == ls[q];
            } while (dup);
            double y[2], C[4];
            p_innov(P, (uint16_t)k, ls[q], y);
            p_cov(P, (uint16_t)k, ls[q], (uint16_t)k, ls[q], C);
            const double det = C[0] * C[3] - C[1] * C[2];
            const double d2 = (C[3] * y[0] * y[0] - 2.0 * C[1] * y[0] * y[1] + C[0] * y[1] * y[1]) / det;
            lslam_assoc_offer(a, (uint16_t)k, ls[q], (float)d2, (float)(-0.5 * d2), 1e30f);
        }
        lslam_assoc_obs_end(a);
    }
}

static lslam_joint_t joint_of(problem_t *P, uint8_t mode, uint16_t budget, float gate, uint32_t cnt[3])
{
    const lslam_joint_t jc = {cb_innov, cb_cov, P, 2u, mode, budget, lslam_joint_z(gate, 2u), &cnt[0], &cnt[1], &cnt[2]};
    return jc;
}

/* the search finds what the exhaustive enumeration finds: the first hypothesis of the most
 * pairings, every prefix jointly compatible; its pairs kept, the others dropped */
static void the_search_is_the_exhaustive_one(void **state)
{
    (void)state;
    lslam_assoc_t *a = calloc(1, sizeof(*a));
    problem_t P;
    uint64_t s = 7;
    int compared = 0, partial = 0;
    for (int trial = 0; trial < 400; trial++) {
        const int m = 2 + trial % (PK - 1);
        random_problem(&P, a, &s, m);
        const float gate = trial % 3 == 0 ? 4.0f : 9.21f;
        enum_t e = {&P, a, m, (double)lslam_joint_z(gate, 2u), -1, {0}, {0}, 0};
        uint16_t ks[PK], ls[PK];
        enumerate(&e, 0, ks, ls, 0);
        lslam_pair_t before[LSLAM_MAX_OBS * LSLAM_MAX_CANDIDATES];
        memcpy(before, a->pair, sizeof(before));
        uint32_t cnt[3] = {0, 0, 0};
        const lslam_joint_t jc = joint_of(&P, 1u, 60000u, gate, cnt);
        lslam_assoc_joint(a, &jc);
        if (e.borderline) continue;
        compared++;
        assert_int_equal(cnt[0], 1);
        assert_int_equal(cnt[2], 0);
        int kept = 0, unpaired = 0;
        for (int j = 0; j < m; j++) {
            int here = 0;
            for (uint16_t i = 0; i < a->n_pair; i++) {
                if (before[i].obs != j) continue;
                if (i == e.best_choice[j]) {
                    assert_int_equal(a->pair[i].lm, before[i].lm); /* the chosen pair stays */
                    here++;
                } else {
                    assert_int_equal(a->pair[i].lm, LSLAM_NONE); /* every other one is dropped */
                }
            }
            kept += here;
            unpaired += e.best_choice[j] < 0;
        }
        assert_int_equal(kept, e.best);
        assert_int_equal(cnt[1], (uint32_t)unpaired);
        partial += e.best < m;
    }
    assert_true(compared >= 380);
    assert_true(partial >= 40 && partial <= compared - 40); /* both kinds of answer were judged */
    free(a);
}

/* a claim refused only for a landmark claimed before in the same scan */
static int claim_once(void *ctx, uint16_t l, uint32_t *id)
{
    uint32_t *seen = ctx;
    if (seen[l] != 0u) return 0;
    seen[l] = 1u;
    *id = 100u + l;
    return 1;
}

/* the case it exists for: landmarks A (0, 0) and B (1, 0), the robot's position uncertain along
 * x (0.6 m sd), the landmarks known; the scan sees A at 0.6 and B at 1.6 (the robot is 0.6 m off).
 * Alone, A's observation is nearer B; jointly, the shared offset explains both: A -> A, B -> B.
 * The greedy resolution of the same pairs gives A's observation B and B's the A left over */
static void a_shared_offset_is_resolved_jointly(void **state)
{
    (void)state;
    lslam_assoc_t *a = calloc(1, sizeof(*a));
    problem_t P;
    memset(&P, 0, sizeof(P));
    P.Sig[0][0] = 0.36;
    P.Sig[1][1] = 0.01;
    for (int i = 2; i < PN; i++) P.Sig[i][i] = 1e-4;
    P.x[2] = 0.0; /* A */
    P.x[4] = 1.0; /* B */
    P.z[0][0] = 0.6; /* A seen (robot at the origin, truly at -0.6) */
    P.z[1][0] = 1.6; /* B seen */
    for (int k = 0; k < 2; k++) {
        P.R[k][0] = P.R[k][2] = 0.0025;
    }
    for (int joint = 0; joint < 2; joint++) {
        lslam_assoc_begin(a);
        for (uint16_t k = 0; k < 2; k++) {
            lslam_assoc_obs_begin(a, k, 0, 0);
            for (uint16_t l = 0; l < 2; l++) {
                double y[2], C[4];
                p_innov(&P, k, l, y);
                p_cov(&P, k, l, k, l, C);
                const double d2 = y[0] * y[0] / C[0] + y[1] * y[1] / C[3];
                lslam_assoc_offer(a, k, l, (float)d2, (float)(-0.5 * d2 - 0.5 * log(C[0] * C[3])), 9.21f);
            }
            lslam_assoc_obs_end(a);
        }
        uint32_t cnt[3] = {0, 0, 0}, conflicts = 0;
        const lslam_joint_t jc = joint_of(&P, 1u, LSLAM_JOINT_BUDGET, 9.21f, cnt);
        if (joint) {
            lslam_assoc_joint(a, &jc);
        }
        uint32_t seen[2] = {0, 0};
        const uint16_t nm = lslam_assoc_resolve(a, claim_once, seen, &conflicts);
        assert_int_equal(nm, 2);
        if (joint) {
            assert_int_equal(cnt[0], 1);
            assert_int_equal(a->match[0], 0); /* A -> A */
            assert_int_equal(a->match[1], 1); /* B -> B */
            assert_int_equal(conflicts, 0);
        } else {
            assert_int_equal(a->match[0], 1); /* A's observation takes B, the nearer */
            assert_int_equal(a->match[1], 0); /* and B's the A left over: both wrong */
            assert_int_equal(conflicts, 1);
        }
    }
    free(a);
}

/* ---- a trivial problem: independent pairs, every one compatible (y = 0.1, S = I) ---------- */
static void t_innov(void *ctx, uint16_t k, uint16_t l, float *y)
{
    (void)ctx;
    (void)k;
    (void)l;
    y[0] = y[1] = 0.1f;
}

static void t_cov(void *ctx, uint16_t k1, uint16_t l1, uint16_t k2, uint16_t l2, float *C)
{
    (void)ctx;
    const float d = k1 == k2 && l1 == l2 ? 1.0f : 0.0f;
    C[0] = C[3] = d;
    C[1] = C[2] = 0.0f;
}

/* observations 0 .. n-1, observation k with candidates own = k + 1 and, when `shared`, landmark 0
 * too (nearer: d2 0.5 against 1) */
static void trivial_scan(lslam_assoc_t *a, uint16_t n, int shared)
{
    lslam_assoc_begin(a);
    for (uint16_t k = 0; k < n; k++) {
        lslam_assoc_obs_begin(a, k, 0, 0);
        if (shared) lslam_assoc_offer(a, k, 0, 0.5f, -0.25f, 9.21f);
        lslam_assoc_offer(a, k, (uint16_t)(k + 1u), 1.0f, -0.5f, 9.21f);
        lslam_assoc_obs_end(a);
    }
}

/* where the search runs and where it stops: mode 1 leaves a scan without ambiguity alone, mode
 * 2 searches it; an observation with a known id takes no part; at most LSLAM_JOINT_MAX
 * observations, the others' pairs to a landmark it chose dropped; a spent budget counted, the
 * pairs left to the greedy resolution when no hypothesis was complete */
static void the_search_runs_where_asked_and_is_bounded(void **state)
{
    (void)state;
    lslam_assoc_t *a = calloc(1, sizeof(*a));
    uint32_t cnt[3] = {0, 0, 0};
    lslam_joint_t jc = {t_innov, t_cov, NULL, 2u, 1u, LSLAM_JOINT_BUDGET, lslam_joint_z(9.21f, 2u), &cnt[0], &cnt[1],
                        &cnt[2]};
    /* no ambiguity: mode 1 does nothing, mode 2 searches and keeps every pair */
    trivial_scan(a, 4, 0);
    lslam_assoc_joint(a, &jc);
    assert_int_equal(cnt[0], 0);
    jc.mode = 2u;
    lslam_assoc_joint(a, &jc);
    assert_int_equal(cnt[0], 1);
    for (uint16_t i = 0; i < a->n_pair; i++) assert_int_equal(a->pair[i].lm, i + 1u);
    jc.mode = 0u;
    lslam_assoc_joint(a, &jc);
    assert_int_equal(cnt[0], 1);
    /* a known observation is not in the test: with one other left there is none */
    jc.mode = 2u;
    trivial_scan(a, 2, 0);
    a->known[1] = 1u;
    lslam_assoc_joint(a, &jc);
    assert_int_equal(cnt[0], 1);
    /* more observations than the test holds, all sharing landmark 0: the first LSLAM_JOINT_MAX
     * are in it, observation 0 takes landmark 0, the others their own; the rest keep their own
     * pairs and lose landmark 0's */
    const uint16_t n = (uint16_t)(LSLAM_JOINT_MAX + 2 <= LSLAM_MAX_OBS ? LSLAM_JOINT_MAX + 2 : LSLAM_MAX_OBS);
    jc.mode = 1u;
    trivial_scan(a, n, 1);
    lslam_assoc_joint(a, &jc);
    assert_int_equal(cnt[0], 2);
    assert_int_equal(cnt[1], 0);
    for (uint16_t i = 0; i < a->n_pair; i++) {
        const uint16_t k = a->pair[i].obs;
        const int to0 = i % 2u == 0u; /* pushed in d2 order: landmark 0 first */
        if (to0) {
            assert_int_equal(a->pair[i].lm, k == 0u ? 0u : LSLAM_NONE);
        } else {
            assert_int_equal(a->pair[i].lm, k == 0u ? LSLAM_NONE : (uint16_t)(k + 1u));
        }
    }
    /* a budget of one test: the first hypothesis cannot be completed, counted, nothing dropped */
    jc.budget = 1u;
    trivial_scan(a, 3, 1);
    lslam_assoc_joint(a, &jc);
    assert_int_equal(cnt[2], 1);
    for (uint16_t i = 0; i < a->n_pair; i++) assert_true(a->pair[i].lm != LSLAM_NONE);
    free(a);
}

/* the joint thresholds: the gate's own dof gives the gate back; others the chi2 quantile of the
 * same probability (99 %: 23.21 for 10 dof, 58.62 for 36) within the approximation's 1 % */
static void the_joint_threshold_keeps_the_gates_probability(void **state)
{
    (void)state;
    for (unsigned d = 2; d <= 3; d++) {
        const float g = d == 2 ? 9.21f : 11.34f;
        assert_true(fabsf(lslam_joint_chi2(lslam_joint_z(g, d), d) - g) < 1e-3f * g);
    }
    const float z = lslam_joint_z(9.21f, 2u);
    assert_true(fabsf(z - 2.326f) < 0.02f);
    assert_true(fabsf(lslam_joint_chi2(z, 10u) - 23.209f) < 0.01f * 23.209f);
    assert_true(fabsf(lslam_joint_chi2(z, 36u) - 58.619f) < 0.01f * 58.619f);
    assert_true(lslam_joint_chi2(z, 4u) > lslam_joint_chi2(z, 2u));
}

/* ---- the dense filters' covariance of two pairs' innovations ----------------------------- */
#define AUG 96 /* the augmented state of the oracles below */

/* C = H1 S H2^T, H rows of width n (dim rows each), S n x n */
static void sandwich(int dim, int n, double H1[3][AUG], double S[AUG][AUG], double H2[3][AUG], double C[9])
{
    for (int a = 0; a < dim; a++) {
        for (int b = 0; b < dim; b++) {
            double v = 0.0;
            for (int i = 0; i < n; i++) {
                if (H1[a][i] == 0.0) continue;
                for (int j = 0; j < n; j++) v += H1[a][i] * S[i][j] * H2[b][j];
            }
            C[dim * a + b] = v;
        }
    }
}

/* the planar L-SLAM: A, B frozen (unseen for the window), C, D in the dense filter, the robot
 * moved since the scan (the heading deviation's variance and its covariance with the position
 * non-zero); three observations placed at the particle's heading. Every pair of pairs against
 * H Sigma H^T over [robot and slots, eta, the frozen landmarks' own blocks], H = [+I at p, -I at
 * theta, +J eta], J = (-z_y, z_x); two pairs of one observation add its noise Q */
static void the_planar_joint_covariance_is_h_sigma_ht(void **state)
{
    lslam_filter_t *f = *state;
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 1);
    p.known_association = 1;
    p.active_window = 1;
    p.slip_m2ps = 0.1f;
    p.sigma_steer_rad = 0.05f;
    const lslam_pose_t start = {0.0f, 0.0f, 0.0f};
    assert_int_equal(lslam_init(f, &p, &start, 3), LSLAM_OK);
    const double pose[3] = {0, 0, 0};
    lslam_obs_t ab[2] = {obs_of(pose, 8.0, 3.0, 1u), obs_of(pose, 10.0, -4.0, 2u)};
    lslam_obs_t cd[2] = {obs_of(pose, 6.0, 5.0, 3u), obs_of(pose, 12.0, 1.0, 4u)};
    assert_int_equal(lslam_control(f, 0, 1.0f, 0.05f), LSLAM_OK);
    assert_int_equal(lslam_observe(f, 0, ab, 2, NULL), LSLAM_OK);
    assert_int_equal(lslam_control(f, 500000, 1.0f, 0.05f), LSLAM_OK);
    assert_int_equal(lslam_observe(f, 500000, cd, 2, NULL), LSLAM_OK);
    assert_int_equal(lslam_control(f, 1000000, 1.0f, 0.05f), LSLAM_OK);
    assert_int_equal(lslam_control(f, 1500000, 1.0f, 0.05f), LSLAM_OK);
    lslam_flush_motion(f); /* the held interval into the particle (as a scan would) */
    lslam_particle_t *pt = &f->particle[0];
    assert_int_equal(pt->n_lm, 4);
    assert_int_equal(pt->lm[0].slot, LSLAM_NONE);
    assert_int_equal(pt->lm[1].slot, LSLAM_NONE);
    assert_true(pt->lm[2].slot != LSLAM_NONE && pt->lm[3].slot != LSLAM_NONE);
    assert_true(pt->hp[0] > 1e-6f && fabsf(pt->hp[1]) + fabsf(pt->hp[2]) > 1e-6f);
    lslam_scratch_t *sc = &f->scratch;
    const float rb[3][2] = {{7.0f, 0.3f}, {11.0f, -0.4f}, {9.0f, 0.9f}};
    for (int k = 0; k < 3; k++) {
        sc->rb[k][0] = rb[k][0];
        sc->rb[k][1] = rb[k][1];
    }
    lslam_obs_place(f, pt->pose[2], pt->x[0], pt->x[1], 3);
    /* the oracle's state: the dense one (n), eta (n), A's block, B's block */
    const int n = 2 + 2 * pt->n_active;
    const int e = n, fa = n + 1, N = n + 5;
    static double S[AUG][AUG];
    memset(S, 0, sizeof(S));
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) S[i][j] = (double)pt->P[packed_index(f->dense_stride, (size_t)i, (size_t)j)];
    S[e][e] = pt->hp[0];
    S[0][e] = S[e][0] = pt->hp[1];
    S[1][e] = S[e][1] = pt->hp[2];
    for (int q = 0; q < 2; q++) {
        const float *Pl = pt->lm[q].P;
        const int b = fa + 2 * q;
        S[b][b] = Pl[0];
        S[b][b + 1] = S[b + 1][b] = Pl[1];
        S[b + 1][b + 1] = Pl[2];
    }
    double worst = 0.0;
    for (uint16_t k1 = 0; k1 < 3; k1++)
        for (uint16_t l1 = 0; l1 < 4; l1++)
            for (uint16_t k2 = 0; k2 < 3; k2++)
                for (uint16_t l2 = 0; l2 < 4; l2++) {
                    double H[2][3][AUG];
                    memset(H, 0, sizeof(H));
                    const uint16_t kk[2] = {k1, k2}, ll[2] = {l1, l2};
                    for (int h = 0; h < 2; h++) {
                        const lslam_landmark_t *lm = &pt->lm[ll[h]];
                        const int t = lm->slot != LSLAM_NONE ? 2 + 2 * lm->slot : fa + 2 * ll[h];
                        const double J[2] = {-sc->z[kk[h]][1], sc->z[kk[h]][0]};
                        for (int c = 0; c < 2; c++) {
                            H[h][c][c] = 1.0;
                            H[h][c][t + c] = -1.0;
                            H[h][c][e] = J[c];
                        }
                    }
                    double C[9];
                    sandwich(2, N, H[0], S, H[1], C);
                    if (k1 == k2) { /* one observation: its noise */
                        C[0] += sc->Q[k1][0];
                        C[1] += sc->Q[k1][1];
                        C[2] += sc->Q[k1][1];
                        C[3] += sc->Q[k1][2];
                    }
                    float G[4];
                    lslam_dense_joint_cov(f, pt, k1, l1, k2, l2, G);
                    for (int q = 0; q < 4; q++) {
                        const double d = fabs((double)G[q] - C[q]) / (1e-3 + fabs(C[q]));
                        worst = d > worst ? d : worst;
                    }
                }
    assert_true(worst < 1e-4);
    /* the innovation: z - (theta - p), theta the slot's mean or the frozen record's */
    for (uint16_t l = 0; l < 4; l++) {
        float y[2];
        lslam_dense_joint_innov(f, pt, 1, l, y);
        float q[2];
        lslam_lm_pos(f, pt, l, q);
        assert_true(fabsf(y[0] - (sc->z[1][0] - (q[0] - pt->x[0]))) < 1e-5f);
        assert_true(fabsf(y[1] - (sc->z[1][1] - (q[1] - pt->x[1]))) < 1e-5f);
    }
}

/* the 6-DoF L-SLAM after laps of the ring with 4 slots (landmarks frozen and in the dense filter),
 * then moved: the same against H Sigma H^T over [robot and slots, eta (3), frozen blocks],
 * H = [+I at p, -I at theta, -J eta], Cov(eta) = Seta, Cov(p, eta) = Cpe */
static void the_6dof_joint_covariance_is_h_sigma_ht(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    ring_params(&prm, LSLAM_FILTER_LSLAM);
    prm.n_particles = 1;
    prm.active_slots = 4;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 5), LSLAM_OK);
    ring_drive(f, 40, 0, NULL, NULL);
    const float u[6] = {0.5f, 0.0f, 0.16f, 0, 0, 0};
    assert_int_equal(lslam3_control(f, 40 * 200000, u), LSLAM_OK);
    assert_int_equal(lslam3_control(f, 41 * 200000, u), LSLAM_OK);
    lslam3_particle_t *pt = &f->particle[0];
    int frozen = 0, dense = 0;
    for (uint16_t l = 0; l < pt->n_lm; l++) {
        frozen += pt->lm[l].slot == LSLAM_NONE;
        dense += pt->lm[l].slot != LSLAM_NONE;
    }
    assert_true(frozen >= 2 && dense >= 2);
    assert_true(pt->Seta[0] > 1e-8f);
    const uint16_t n_obs = 3;
    for (uint16_t k = 0; k < n_obs; k++) {
        const float zb[3] = {2.0f + 0.3f * k, -0.4f + 0.5f * k, 0.2f - 0.2f * k};
        memcpy(f->pts[k].z, zb, sizeof(zb));
        const float Q[6] = {0.01f, 0.001f, 0.0f, 0.02f, -0.002f, 0.015f};
        memcpy(f->pts[k].Q, Q, sizeof(Q));
        f->pts[k].id = LSLAM_ID_UNKNOWN;
    }
    lslam3_place(f, pt, n_obs, 1);
    /* landmarks: the first two frozen and the first two dense ones */
    uint16_t ls[4];
    int nl = 0;
    for (uint16_t l = 0; l < pt->n_lm && nl < 2; l++)
        if (pt->lm[l].slot == LSLAM_NONE) ls[nl++] = l;
    for (uint16_t l = 0; l < pt->n_lm && nl < 4; l++)
        if (pt->lm[l].slot != LSLAM_NONE) ls[nl++] = l;
    const int n = 3 + 3 * pt->n_active;
    const int e = n, fb = n + 3, N = n + 9;
    assert_true(N <= AUG);
    static double S[AUG][AUG];
    memset(S, 0, sizeof(S));
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) S[i][j] = (double)lslam_dkf_get(pt->P, DIM3, (uint32_t)i, (uint32_t)j);
    for (int c = 0; c < 3; c++) {
        for (int d = 0; d < 3; d++) {
            const int q = c <= d ? lslam_sym_index(3, c, d) : lslam_sym_index(3, d, c);
            S[e + c][e + d] = pt->Seta[q];
            S[c][e + d] = S[e + d][c] = pt->Cpe[3 * c + d];
            for (int h = 0; h < 2; h++) S[fb + 3 * h + c][fb + 3 * h + d] = pt->lm[ls[h]].P[q];
        }
    }
    double worst = 0.0;
    for (uint16_t k1 = 0; k1 < n_obs; k1++)
        for (int i1 = 0; i1 < 4; i1++)
            for (uint16_t k2 = 0; k2 < n_obs; k2++)
                for (int i2 = 0; i2 < 4; i2++) {
                    double H[2][3][AUG];
                    memset(H, 0, sizeof(H));
                    const uint16_t kk[2] = {k1, k2};
                    const int ii[2] = {i1, i2};
                    for (int h = 0; h < 2; h++) {
                        const lslam3_landmark_t *lm = &pt->lm[ls[ii[h]]];
                        const int t = lm->slot != LSLAM_NONE ? lslam3_slot_index(lm->slot) : fb + 3 * ii[h];
                        const float *J = f->Jeta[kk[h]];
                        for (int c = 0; c < 3; c++) {
                            H[h][c][c] = 1.0;
                            H[h][c][t + c] = -1.0;
                            for (int q = 0; q < 3; q++) H[h][c][e + q] = -(double)J[3 * c + q];
                        }
                    }
                    double C[9];
                    sandwich(3, N, H[0], S, H[1], C);
                    if (k1 == k2) { /* one observation: its noise */
                        for (int c = 0; c < 3; c++)
                            for (int d = 0; d < 3; d++)
                                C[3 * c + d] += f->Q[k1][c <= d ? lslam_sym_index(3, c, d) : lslam_sym_index(3, d, c)];
                    }
                    float G[9];
                    lslam3_dense_joint_cov(f, pt, k1, ls[i1], k2, ls[i2], G);
                    for (int q = 0; q < 9; q++) {
                        const double d = fabs((double)G[q] - C[q]) / (1e-4 + fabs(C[q]));
                        worst = d > worst ? d : worst;
                    }
                }
    assert_true(worst < 1e-4);
    for (int i = 0; i < 4; i++) {
        float y[3];
        lslam3_dense_joint_innov(f, pt, 2, ls[i], y);
        const lslam3_landmark_t *lm = &pt->lm[ls[i]];
        for (int c = 0; c < 3; c++) {
            const float t = lm->slot != LSLAM_NONE ? pt->x[lslam3_slot_index(lm->slot) + c] : lm->m[c];
            assert_true(fabsf(y[c] - (f->z[2][c] - (t - pt->x[c]))) < 1e-5f);
        }
    }
    free(f);
}

/* through the planar filter: two landmarks 1 m apart mapped from the start, the robot then
 * uncertain along its way (wheel slip, the heading known) and 0.6 m short of where it thinks:
 * each particle's greedy association crosses the two observations, the joint search does not */
static void the_filter_resolves_a_shared_offset_jointly(void **state)
{
    lslam_filter_t *f = *state;
    for (uint8_t joint = 0; joint <= 1; joint++) {
        lslam_params_t p;
        bicycle_params(&p, LSLAM_FILTER_LSLAM, 4);
        p.sigma_v_mps = 0.0f;
        p.sigma_steer_rad = 0.0f;
        p.slip_m2ps = 0.36f;
        p.sigma_range_m = 0.02f;
        p.sigma_bearing_rad = 0.0005f;
        p.resample_ess_frac = 0.0f;
        p.joint_compat = joint;
        const lslam_pose_t start = {0.0f, 0.0f, 0.0f};
        assert_int_equal(lslam_init(f, &p, &start, 9), LSLAM_OK);
        const double at[3] = {0, 0, 0};
        lslam_obs_t ab[2] = {obs_of(at, 10.0, 0.0, LSLAM_ID_UNKNOWN), obs_of(at, 11.0, 0.0, LSLAM_ID_UNKNOWN)};
        assert_int_equal(lslam_control(f, 0, 0.0f, 0.0f), LSLAM_OK);
        assert_int_equal(lslam_observe(f, 0, ab, 2, NULL), LSLAM_OK);
        assert_int_equal(lslam_control(f, 1000000, 0.0f, 0.0f), LSLAM_OK);
        const double truly[3] = {-0.6, 0, 0};
        lslam_obs_t z[2] = {obs_of(truly, 10.0, 0.0, LSLAM_ID_UNKNOWN), obs_of(truly, 11.0, 0.0, LSLAM_ID_UNKNOWN)};
        assert_int_equal(lslam_observe(f, 1000000, z, 2, NULL), LSLAM_OK);
        for (uint16_t i = 0; i < p.n_particles; i++) {
            lslam_landmark_est_t a, b;
            assert_int_equal(lslam_landmark_count(f, i), 2);
            assert_int_equal(lslam_landmark_get(f, i, 0, &a), LSLAM_OK);
            assert_int_equal(lslam_landmark_get(f, i, 1, &b), LSLAM_OK);
            const uint32_t first = lslam_obs_landmark(f, i, 0), second = lslam_obs_landmark(f, i, 1);
            if (joint) {
                assert_int_equal(first, a.id);
                assert_int_equal(second, b.id);
            } else {
                assert_int_equal(first, b.id);
                assert_int_equal(second, a.id);
            }
        }
        assert_int_equal(f->cnt.joint_runs, joint ? p.n_particles : 0u);
        p.joint_compat = 3;
        assert_int_equal(lslam_params_check(&p, NULL), LSLAM_ERR_CONFIG);
    }
}

/* the planar filter's joint threshold is the gate's probability at 2 dof a row: two landmarks
 * seen with opposite sideways errors whose joint NIS is 12.1 - within the 99 % threshold of 4 dof
 * (13.28), beyond what the gate's value read at 3 dof a row would give (11.0): both paired */
static void the_filter_joint_threshold_is_the_gates_probability(void **state)
{
    lslam_filter_t *f = *state;
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 1);
    p.sigma_v_mps = 0.0f;
    p.sigma_steer_rad = 0.0f;
    p.slip_m2ps = 0.25f;
    p.sigma_range_m = 0.02f;
    p.sigma_bearing_rad = 0.0005f;
    p.heading_proposal = 0;
    p.joint_compat = 2;
    p.gate_chi2 = p.new_chi2 = 9.21f; /* 99 % at 2 dof */
    const double at[3] = {0, 0, 0};
    double d = 0.02;
    for (int pass = 0; pass < 2; pass++) {
        const lslam_pose_t start = {0.0f, 0.0f, 0.0f};
        assert_int_equal(lslam_init(f, &p, &start, 5), LSLAM_OK);
        lslam_obs_t ab[2] = {obs_of(at, 10.0, 0.0, LSLAM_ID_UNKNOWN), obs_of(at, 10.0, 3.0, LSLAM_ID_UNKNOWN)};
        assert_int_equal(lslam_control(f, 0, 0.0f, 0.0f), LSLAM_OK);
        assert_int_equal(lslam_observe(f, 0, ab, 2, NULL), LSLAM_OK);
        assert_int_equal(lslam_control(f, 1000000, 0.0f, 0.0f), LSLAM_OK);
        lslam_obs_t z[2] = {obs_of(at, 10.0, d, LSLAM_ID_UNKNOWN), obs_of(at, 10.0, 3.0 - d, LSLAM_ID_UNKNOWN)};
        /* the joint NIS of (0 -> A, 1 -> B) from the filter's own terms, in double */
        lslam_flush_motion(f);
        lslam_particle_t *pt = &f->particle[0];
        for (int k = 0; k < 2; k++) {
            f->scratch.rb[k][0] = z[k].range_m;
            f->scratch.rb[k][1] = z[k].bearing_rad;
        }
        lslam_obs_place(f, pt->pose[2], pt->x[0], pt->x[1], 2);
        double A[NMAX][NMAX + 1];
        for (uint16_t i = 0; i < 2; i++) {
            float y[2];
            lslam_dense_joint_innov(f, pt, i, i, y);
            for (uint16_t j = 0; j < 2; j++) {
                float C[4];
                lslam_dense_joint_cov(f, pt, i, i, j, j, C);
                for (int a = 0; a < 2; a++)
                    for (int b = 0; b < 2; b++) A[2 * i + a][2 * j + b] = C[2 * a + b];
            }
            A[2 * i][4] = y[0];
            A[2 * i + 1][4] = y[1];
        }
        const double nis = nis_of(A, 4);
        if (pass == 0) { /* the sideways error that makes it 12 (the NIS goes with its square) */
            d *= sqrt(12.1 / nis);
            continue;
        }
        assert_true(nis > 11.8 && nis < 12.4);
        assert_true(lslam_joint_chi2(lslam_joint_z(9.21f, 3u), 4u) < 11.1f); /* what 3 dof would give */
        assert_true(lslam_joint_chi2(lslam_joint_z(9.21f, 2u), 4u) > 13.0f);
        assert_int_equal(lslam_observe(f, 1000000, z, 2, NULL), LSLAM_OK);
        assert_int_equal(f->cnt.joint_runs, 1);
        assert_int_equal(f->cnt.joint_unpaired, 0);
        lslam_landmark_est_t a, b;
        assert_int_equal(lslam_landmark_get(f, 0, 0, &a), LSLAM_OK);
        assert_int_equal(lslam_landmark_get(f, 0, 1, &b), LSLAM_OK);
        assert_int_equal(lslam_obs_landmark(f, 0, 0), a.id);
        assert_int_equal(lslam_obs_landmark(f, 0, 1), b.id);
    }
}

/* the same through the 6-DoF filter (points in the body frame, the rotation known, the robot's
 * position uncertain from its velocity noise): the offset 1 sd of the robot's x, the landmarks
 * 5/3 sd apart as above - the greedy choice crosses them, the joint search does not */
static void the_6dof_filter_resolves_a_shared_offset_jointly(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.kind = LSLAM_FILTER_LSLAM;
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.n_particles = 1;
    prm.sigma_v_mps[0] = 0.6f;
    prm.sigma_v_mps[1] = prm.sigma_v_mps[2] = 0.01f;
    prm.sigma_w_rps[0] = prm.sigma_w_rps[1] = prm.sigma_w_rps[2] = 0.0f;
    prm.rotation_proposal = 0;
    prm.sampled_association = 0;
    const float u[6] = {0, 0, 0, 0, 0, 0};
    double sd = 0.0;
    for (int pass = 0; pass < 3; pass++) {
        prm.joint_compat = (uint8_t)(pass == 2 ? 1 : 0);
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
        const double s = pass == 0 ? 1.0 : 5.0 / 3.0 * sd, o = sd;
        const lslam3_point_t ab[2] = {{{3.0f, 0.0f, 0.0f}, {1e-4f, 0, 0, 1e-4f, 0, 1e-4f}, LSLAM_ID_UNKNOWN},
                                      {{(float)(3.0 + s), 0.0f, 0.0f}, {1e-4f, 0, 0, 1e-4f, 0, 1e-4f}, LSLAM_ID_UNKNOWN}};
        assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
        assert_int_equal(lslam3_observe_points(f, 0, ab, 2, NULL), LSLAM_OK);
        for (int k = 1; k <= 10; k++) assert_int_equal(lslam3_control(f, k * 100000, u), LSLAM_OK);
        if (pass == 0) { /* the probe: the robot's x uncertainty after the second */
            sd = sqrt((double)lslam_dkf_get(f->particle[0].P, DIM3, 0, 0));
            assert_true(sd > 0.05);
            continue;
        }
        lslam3_point_t z[2] = {ab[0], ab[1]};
        z[0].z[0] += (float)o;
        z[1].z[0] += (float)o;
        assert_int_equal(lslam3_observe_points(f, 1000000, z, 2, NULL), LSLAM_OK);
        assert_int_equal(f->particle[0].n_lm, 2);
        if (pass == 2) {
            assert_int_equal(f->as.match[0], 0); /* A -> A */
            assert_int_equal(f->as.match[1], 1); /* B -> B */
            assert_int_equal(f->cnt.joint_runs, 1);
        } else {
            assert_int_equal(f->as.match[0], 1); /* A's observation takes B */
            assert_int_equal(f->as.match[1], 0);
        }
    }
    free(f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_search_is_the_exhaustive_one),
        cmocka_unit_test(a_shared_offset_is_resolved_jointly),
        cmocka_unit_test(the_search_runs_where_asked_and_is_bounded),
        cmocka_unit_test(the_joint_threshold_keeps_the_gates_probability),
        cmocka_unit_test_setup_teardown(the_planar_joint_covariance_is_h_sigma_ht, filter_setup, filter_teardown),
        cmocka_unit_test(the_6dof_joint_covariance_is_h_sigma_ht),
        cmocka_unit_test_setup_teardown(the_filter_resolves_a_shared_offset_jointly, filter_setup, filter_teardown),
        cmocka_unit_test(the_6dof_filter_resolves_a_shared_offset_jointly),
        cmocka_unit_test_setup_teardown(the_filter_joint_threshold_is_the_gates_probability, filter_setup,
                                        filter_teardown),
    };
    return cmocka_run_group_tests_name("joint", tests, NULL, NULL);
}
