/* The 6-DoF L-SLAM filters (src/dense3.c, src/active.h): the bounded variant exact while
 * nothing freezes, freezing keeping the marginal, re-entry conservative (and exact from a known
 * pose), a full dense filter and a re-entry without a slot counted, the rotation proposal drawing
 * from the posterior in both orders, max_updates bounding a scan's updates. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "helpers.h"
#include "helpers3.h"
#include "internal3.h"

/* exact variant, more landmarks than the dense filter holds: the rest are counted, the mapped
 * ones kept */
static void a_full_dense_filter_is_counted(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.kind = LSLAM_FILTER_LSLAM_EXACT;
    prm.n_particles = 2;
    prm.known_association = 1; /* every id a new landmark */
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
    lslam3_obs_t obs[LSLAM3_MAX_OBS];
    uint32_t id = 0;
    int64_t t = 0;
    while (id < LSLAM3_MAX_ACTIVE + 10u) {
        const uint16_t n = some_obs(obs, 5, id);
        assert_int_equal(lslam3_observe(f, t, obs, n, NULL), LSLAM_OK);
        id += n;
        t += 100000;
    }
    for (uint16_t i = 0; i < prm.n_particles; i++) {
        assert_int_equal(lslam3_landmark_count(f, i), LSLAM3_MAX_ACTIVE);
        uint32_t lid;
        assert_int_equal(lslam3_landmark_get(f, i, LSLAM3_MAX_ACTIVE - 1u, NULL, NULL, &lid), LSLAM_OK);
        assert_int_equal(lid, LSLAM3_MAX_ACTIVE - 1u);
    }
    assert_int_equal(lslam3_counters(f)->pool_full, (id - LSLAM3_MAX_ACTIVE) * prm.n_particles);
    assert_int_equal(lslam3_landmark_get(f, 0, LSLAM3_MAX_ACTIVE, NULL, NULL, NULL), LSLAM_ERR_ARG);
    free(f);
}

/* bounded variant with the rotation proposal, every slot holding a landmark seen in this scan: a
 * frozen landmark matched again finds no slot to re-enter (dense_full) and its observation
 * weighs p0 as an ignored one - it is decided ignored, not left matched without an update */
static void a_reentry_without_a_slot_weighs_as_ignored(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.n_particles = 1;
    prm.active_slots = 2;
    prm.known_association = 1;
    prm.rotation_proposal = 1;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
    lslam3_obs_t obs[3];
    const uint16_t n = some_obs(obs, 3, 7u);
    const float u[6] = {0.0f, 0.0f, 0.0f, 0, 0, 0};
    assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
    assert_int_equal(lslam3_observe(f, 0, obs, n, NULL), LSLAM_OK); /* two active, the third frozen */
    assert_int_equal(lslam3_active_count(f, 0), 2);
    assert_int_equal(lslam3_landmark_count(f, 0), 3);
    const uint32_t full0 = lslam3_counters(f)->dense_full;
    assert_int_equal(lslam3_control(f, 100000, u), LSLAM_OK);
    assert_int_equal(lslam3_observe(f, 100000, obs, n, NULL), LSLAM_OK);
    assert_int_equal(lslam3_counters(f)->dense_full, full0 + 1u);
    int ignored = 0;
    for (uint16_t k = 0; k < n; k++) {
        ignored += f->as.decision[k] == 3 /* LSLAM_DEC_IGNORE */;
    }
    assert_int_equal(ignored, 1);
    assert_int_equal(lslam3_counters(f)->updates, 2u);
    free(f);
}

/* a new landmark the bounded variant cannot give a slot starts frozen with its marginal: the
 * robot's position covariance at that moment (its robot-explained part, Pdep) plus the
 * sighting's, R Q R^T */
static void a_landmark_started_without_a_slot_keeps_its_marginal(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.n_particles = 1;
    prm.active_slots = 1;
    prm.known_association = 1;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 3), LSLAM_OK);
    const float u[6] = {1.0f, 0.2f, 0.1f, 0, 0, 0};
    for (int k = 0; k <= 5; k++) {
        assert_int_equal(lslam3_control(f, (int64_t)k * 100000, u), LSLAM_OK);
    }
    lslam3_point_t pts[2] = {{{2.0f, 0.5f, 0.1f}, {0.02f, 0.0f, 0.0f, 0.02f, 0.0f, 0.02f}, 1u},
                             {{1.0f, -0.6f, 0.3f}, {0.03f, 0.004f, -0.002f, 0.02f, 0.003f, 0.01f}, 2u}};
    assert_int_equal(lslam3_observe_points(f, 500000, pts, 2, NULL), LSLAM_OK);
    const lslam3_particle_t *pt = &f->particle[0];
    assert_int_equal(pt->n_active, 1);
    assert_int_equal(pt->n_lm, 2);
    const lslam3_landmark_t *lm = &pt->lm[1];
    assert_int_equal(lm->slot, LSLAM_NONE);
    /* R Q R^T of the second point at the particle's rotation */
    double Qb[3][3], Qw[3][3];
    for (int c = 0; c < 3; c++)
        for (int d = 0; d < 3; d++) {
            const int a = c < d ? c : d, b = c < d ? d : c;
            Qb[c][d] = pts[1].Q[a == 0 ? b : a + b + 1];
        }
    for (int c = 0; c < 3; c++)
        for (int d = 0; d < 3; d++) {
            double v = 0;
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++) v += (double)pt->R[3 * c + a] * Qb[a][b] * pt->R[3 * d + b];
            Qw[c][d] = v;
        }
    for (int c = 0; c < 3; c++) {
        for (int d = c; d < 3; d++) {
            const int q = c == 0 ? d : c + d + 1;
            const double ppp = pt->P[c * LSLAM3_DENSE_DIM - c * (c - 1) / 2 + (d - c)];
            assert_true(fabs((double)lm->Pdep[q] - ppp) < 1e-6 + 1e-4 * fabs(ppp));
            assert_true(fabs((double)lm->P[q] - ((double)lm->Pdep[q] + Qw[c][d])) < 1e-6);
        }
    }
    assert_true(lm->Pdep[0] > 1e-4f); /* the robot's position is uncertain by then */
    free(f);
}

/* the bounded variant with room for every landmark and a window longer than the drive never
 * freezes: it is the exact filter, bit for bit */
static void bounded_with_room_is_exact(void **state)
{
    (void)state;
    lslam3_filter_t *a = new_filter3();
    lslam3_filter_t *b = new_filter3();
    lslam3_params_t pa, pb;
    ring_params(&pa, LSLAM_FILTER_LSLAM_EXACT);
    ring_params(&pb, LSLAM_FILTER_LSLAM);
    pb.active_slots = LSLAM3_MAX_ACTIVE; /* and the default: no freezing by age */
    assert_int_equal(lslam3_init(a, &pa, k_p0, k_R0, 5), LSLAM_OK);
    assert_int_equal(lslam3_init(b, &pb, k_p0, k_R0, 5), LSLAM_OK);
    ring_drive(a, 250, 0, NULL, NULL);
    ring_drive(b, 250, 0, NULL, NULL);
    assert_int_equal(lslam3_counters(b)->frozen, 0);
    assert_true(lslam3_landmark_count(a, 0) == RING);
    for (uint16_t i = 0; i < pa.n_particles; i++) {
        const lslam3_particle_t *x = &a->particle[i], *y = &b->particle[i];
        assert_int_equal(x->n_lm, y->n_lm);
        assert_memory_equal(x->R, y->R, sizeof(x->R));
        assert_memory_equal(x->x, y->x, sizeof(x->x));
        assert_memory_equal(x->P, y->P, sizeof(x->P));
        assert_true(lslam3_log_weight(a, i) == lslam3_log_weight(b, i));
    }
    free(a);
    free(b);
}

/* standing at the known start pose, more landmarks in view than slots: each scan freezes some
 * and re-enters others. Mapped from a known pose, a landmark is independent of everything else
 * (its robot-explained part is 0), so it re-enters exactly, without the intersection's 1 / w:
 * every variance only shrinks as the same landmarks are seen again (it grew by 20 per re-entry
 * when the intersection ran anyway, and float cancellation then drove one negative) */
static void reentry_from_a_known_pose_does_not_inflate(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    ring_params(&prm, LSLAM_FILTER_LSLAM);
    prm.n_particles = 2;
    prm.active_slots = 3;
    prm.active_window = 1; /* a landmark not seen in a scan is frozen at its end */
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 5), LSLAM_OK);
    lslam3_obs_t a[3], b[3];
    some_obs(a, 3, 0);
    some_obs(b, 3, 3);
    for (uint16_t k = 0; k < 3; k++) b[k].az_rad += 1.0f; /* landmarks 3..5 elsewhere */
    float first[6];
    for (int scan = 0; scan < 12; scan++) {
        assert_int_equal(lslam3_observe(f, 100000 * (scan + 1), scan % 2 ? b : a, 3, NULL), LSLAM_OK);
        float m[3], P[6];
        assert_int_equal(lslam3_landmark_get(f, 0, 0, m, P, NULL), LSLAM_OK);
        if (scan == 0) {
            memcpy(first, P, sizeof(P));
        }
        for (int q = 0; q < 6; q += 3) assert_true(P[q] <= first[q] * (1.0f + 1e-5f));
        assert_true(P[5] <= first[5] * (1.0f + 1e-5f));
    }
    const lslam3_counters_t *c = lslam3_counters(f);
    assert_true(c->reentered >= 20u); /* 3 per particle and scan after the first two */
    assert_int_equal(c->psd_repairs, 0);
    float m[3], P[6];
    assert_int_equal(lslam3_landmark_get(f, 0, 0, m, P, NULL), LSLAM_OK);
    assert_true(P[0] < 0.5f * first[0]); /* seen 6 times: its variance about a sixth */
    free(f);
}

/* freezing keeps a landmark's mean and marginal covariance exactly (scans without observations:
 * nothing else moves them), a frozen landmark stays as it is while unseen, and re-enters when
 * seen again */
static void freezing_keeps_the_marginal(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    ring_params(&prm, LSLAM_FILTER_LSLAM);
    prm.n_particles = 1;
    prm.active_window = 3;
    assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 5), LSLAM_OK);
    lslam3_obs_t obs[8];
    const float u[6] = {0.5f, 0.0f, 0.0f, 0, 0, 0};
    assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
    assert_int_equal(lslam3_observe(f, 100000, obs, some_obs(obs, 5, 0), NULL), LSLAM_OK);
    assert_int_equal(lslam3_observe(f, 200000, obs, some_obs(obs, 3, 5), NULL), LSLAM_OK); /* 5..7 */
    float m0[5][3], P0[5][6];
    for (uint16_t l = 0; l < 5; l++) assert_int_equal(lslam3_landmark_get(f, 0, l, m0[l], P0[l], NULL), LSLAM_OK);
    assert_int_equal(lslam3_active_count(f, 0), 8);
    /* scans 3 and 4 without observations: 0..4 unseen for 3 scans at the end of scan 4 */
    assert_int_equal(lslam3_observe(f, 300000, NULL, 0, NULL), LSLAM_OK);
    assert_int_equal(lslam3_active_count(f, 0), 8);
    assert_int_equal(lslam3_observe(f, 400000, NULL, 0, NULL), LSLAM_OK);
    assert_int_equal(lslam3_active_count(f, 0), 3);
    assert_int_equal(lslam3_counters(f)->frozen, 5);
    for (int rep = 0; rep < 2; rep++) {
        for (uint16_t l = 0; l < 5; l++) {
            float m[3], P[6];
            uint32_t id;
            assert_int_equal(lslam3_landmark_get(f, 0, l, m, P, &id), LSLAM_OK);
            assert_int_equal(id, l);
            assert_memory_equal(m, m0[l], sizeof(m));
            assert_memory_equal(P, P0[l], sizeof(P));
        }
        /* 5..7 seen again: updates in the dense filter leave the frozen ones as they are */
        assert_int_equal(lslam3_observe(f, 500000 + 100000 * rep, obs, some_obs(obs, 3, 5), NULL), LSLAM_OK);
    }
    assert_int_equal(lslam3_counters(f)->reentered, 0);
    assert_int_equal(lslam3_observe(f, 800000, obs, some_obs(obs, 5, 0), NULL), LSLAM_OK);
    assert_int_equal(lslam3_counters(f)->reentered, 5);
    assert_int_equal(lslam3_active_count(f, 0), 8);
    assert_int_equal(lslam3_landmark_count(f, 0), 8);
    free(f);
}

/* Sylvester: the packed 3x3 A - B is positive semi-definite (within tol of the scale) */
static int dominates(const float A[6], const float B[6], float tol)
{
    double D[6];
    for (int i = 0; i < 6; i++) D[i] = (double)A[i] - (double)B[i];
    const double s = tol * ((double)B[0] + B[3] + B[5]);
    const double m1 = D[0], m2 = D[0] * D[3] - D[1] * D[1];
    const double m3 = D[0] * (D[3] * D[5] - D[4] * D[4]) - D[1] * (D[1] * D[5] - D[4] * D[2]) +
                      D[2] * (D[1] * D[4] - D[3] * D[2]);
    return m1 >= -s && D[3] >= -s && D[5] >= -s && m2 >= -s * s && m3 >= -s * s * s;
}

/* soundness: on the same (given) rotations the bounded filter's covariances - the robot's and
 * every landmark's - never fall below the exact filter's, however often its landmarks are frozen
 * and re-entered: covariance intersection bounds the correlations it drops */
static void reentry_is_conservative(void **state)
{
    (void)state;
    for (int split = 0; split <= 1; split++) {
        lslam3_filter_t *a = new_filter3();
        lslam3_filter_t *b = new_filter3();
        lslam3_params_t pa, pb;
        ring_params(&pa, LSLAM_FILTER_LSLAM_EXACT);
        ring_params(&pb, LSLAM_FILTER_LSLAM);
        pa.n_particles = pb.n_particles = 1;
        pb.active_window = 2;
        pb.active_slots = 6;
        pb.ci_split = (uint8_t)split;
        /* the rigid body: velocity noise on every axis, the robot's covariance full rank (the
         * airplane's, along its heading only, stays singular on a level circle) */
        pa.motion = pb.motion = LSLAM3_MOTION_RIGID;
        assert_int_equal(lslam3_init(a, &pa, k_p0, k_R0, 5), LSLAM_OK);
        assert_int_equal(lslam3_init(b, &pb, k_p0, k_R0, 5), LSLAM_OK);
        ring_drive(a, 400, 1, NULL, NULL);
        ring_drive(b, 400, 1, NULL, NULL);
        assert_true(lslam3_counters(b)->reentered > 20);
        float Pa[6], Pb[6];
        assert_int_equal(lslam3_particle_pose(a, 0, NULL, Pa, NULL), LSLAM_OK);
        assert_int_equal(lslam3_particle_pose(b, 0, NULL, Pb, NULL), LSLAM_OK);
        print_message("  split %d: robot variance x %.3g (exact %.3g)\n", split, (double)Pb[0], (double)Pa[0]);
        assert_true(dominates(Pb, Pa, 1e-4f));
        for (uint16_t l = 0; l < RING; l++) {
            assert_int_equal(lslam3_landmark_get(a, 0, l, NULL, Pa, NULL), LSLAM_OK);
            assert_int_equal(lslam3_landmark_get(b, 0, l, NULL, Pb, NULL), LSLAM_OK);
            assert_true(dominates(Pb, Pa, 1e-4f));
        }
        free(a);
        free(b);
    }
}

/* L-SLAM's rotation proposal is the rotation deviation's posterior given the scan, and the
 * rotation is drawn from it: a landmark mapped from the start, the vehicle then turning on the
 * spot with rate noise only (position known), one sighting of the landmark (a body point): every
 * particle has the same predicted Gaussian (rotation mean from the measured rates, deviation
 * N(0, Seta)); the drawn rotations' deviations eta = log(R^T R_i) must have the posterior's mean
 * and covariance, in closed form: z - (m - p) = J eta + e, J = [z]x R, e ~ N(0, P_l + R Q R^T);
 * and each particle's landmark is the linear posterior given its drawn eta. Both orders of the
 * draw (densekf.h): a one-landmark state takes the augmented one, a state with 12 more landmarks
 * (mapped from the known start, so independent of the rest) the deviation drawn first */
static void proposal_draws(int extra)
{
    lslam3_filter_t *f = new_filter3();
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.motion = LSLAM3_MOTION_RIGID;
    prm.rotation_proposal = 1;
    prm.n_particles = 100;
    prm.known_association = 1;
    prm.resample_ess_frac = 0.0f;
    for (int c = 0; c < 3; c++) prm.sigma_v_mps[c] = 0.0f;
    prm.sigma_w_rps[0] = 0.03f;
    prm.sigma_w_rps[1] = 0.05f;
    prm.sigma_w_rps[2] = 0.04f;
    const float u[6] = {0, 0, 0, 0.02f, 0.0f, 0.3f};
    const float Q[6] = {0.002f, 0.0002f, 0.0f, 0.003f, -0.0001f, 0.0025f};
    const float lm[3] = {k_p0[0] + 4.0f, k_p0[1] + 1.0f, k_p0[2] + 0.5f};
    double sum[3] = {0}, sum2[3][3] = {{0}}, mu[3] = {0}, Sp[3][3] = {{0}}, worst_lm = 0, worst_new = 0;
    const int runs = 20;
    uint32_t first = 0;
    for (int seed = 1; seed <= runs; seed++) {
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, (uint64_t)seed), LSLAM_OK);
        assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
        lslam3_point_t pt;
        for (int i = 0; i < 3; i++) pt.z[i] = lm[i] - k_p0[i];
        memcpy(pt.Q, Q, sizeof(Q));
        pt.id = 1;
        /* the extra landmarks, mapped from the known start too, are independent of the one seen
         * later and of the rotation: they only make the state larger */
        lslam3_point_t start[13];
        start[0] = pt;
        for (int j = 1; j <= extra; j++) {
            start[j] = pt;
            start[j].z[0] += 2.0f * (float)j;
            start[j].z[1] -= 1.5f * (float)(j % 3);
            start[j].id = (uint32_t)(1 + j);
        }
        assert_int_equal(lslam3_observe_points(f, 0, start, (uint16_t)(1 + extra), NULL), LSLAM_OK);
        const uint32_t first0 = f->cnt.eta_first;
        assert_int_equal(lslam3_control(f, 1000000, u), LSLAM_OK); /* 1 s turning on the spot */
        const lslam3_particle_t *p0 = &f->particle[0];
        float R[9];
        memcpy(R, p0->R, sizeof(R));
        double Se[3][3];
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) Se[a][b] = p0->Seta[a <= b ? (a == 0 ? b : a + b + 1) : (b == 0 ? a : a + b + 1)];
        /* the sighting: the landmark seen from a rotation turned by a fixed deviation */
        const float dev[3] = {0.05f, -0.08f, 0.1f};
        float Rt[9];
        memcpy(Rt, R, sizeof(Rt));
        lslam_r3_rotate_body(Rt, dev);
        const float dw[3] = {lm[0] - k_p0[0], lm[1] - k_p0[1], lm[2] - k_p0[2]};
        for (int i = 0; i < 3; i++) pt.z[i] = Rt[i] * dw[0] + Rt[3 + i] * dw[1] + Rt[6 + i] * dw[2];
        /* closed form, double: zw = R z, J = [zw]x R, T = P_l + R Q R^T (P_l = Q from the start) */
        double zw[3], Rd[3][3], Qd[3][3] = {{Q[0], Q[1], Q[2]}, {Q[1], Q[3], Q[4]}, {Q[2], Q[4], Q[5]}};
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) Rd[a][b] = R[3 * a + b];
        for (int a = 0; a < 3; a++) zw[a] = Rd[a][0] * pt.z[0] + Rd[a][1] * pt.z[1] + Rd[a][2] * pt.z[2];
        const double Kx[3][3] = {{0, -zw[2], zw[1]}, {zw[2], 0, -zw[0]}, {-zw[1], zw[0], 0}};
        double J[3][3], T[3][3];
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) {
                J[a][b] = Kx[a][0] * Rd[0][b] + Kx[a][1] * Rd[1][b] + Kx[a][2] * Rd[2][b];
                double v = Qd[a][b];
                for (int c = 0; c < 3; c++)
                    for (int d = 0; d < 3; d++) v += Rd[a][c] * Qd[c][d] * Rd[b][d];
                T[a][b] = v;
            }
        double Ti[3][3];
        inv3(T, Ti);
        /* G = J Se J^T + T; gain Kg = Se J^T G^-1 */
        double G[3][3], SJ[3][3], Gi[3][3];
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) {
                SJ[a][b] = 0;
                for (int c = 0; c < 3; c++) SJ[a][b] += Se[a][c] * J[b][c];
            }
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) {
                G[a][b] = T[a][b];
                for (int c = 0; c < 3; c++) G[a][b] += J[a][c] * SJ[c][b];
            }
        inv3(G, Gi);
        double y[3];
        for (int a = 0; a < 3; a++) y[a] = zw[a] - (lm[a] - k_p0[a]);
        for (int a = 0; a < 3; a++) {
            mu[a] = 0;
            for (int b = 0; b < 3; b++)
                for (int c = 0; c < 3; c++) mu[a] += SJ[a][b] * Gi[b][c] * y[c];
            for (int b = 0; b < 3; b++) {
                double v = Se[a][b];
                for (int c = 0; c < 3; c++)
                    for (int d = 0; d < 3; d++) v -= SJ[a][c] * Gi[c][d] * SJ[b][d];
                Sp[a][b] = v;
            }
        }
        /* with a new landmark in the same scan: it does not inform the rotation, and it is
         * mapped at each particle's drawn rotation, p + R_i z */
        lslam3_point_t two[2] = {pt, pt};
        const float znew[3] = {1.5f, -2.0f, 0.7f};
        memcpy(two[1].z, znew, sizeof(znew));
        two[1].id = 99u;
        assert_int_equal(lslam3_observe_points(f, 1000000, two, 2, NULL), LSLAM_OK);
        first += f->cnt.eta_first - first0;
        for (uint16_t i = 0; i < prm.n_particles; i++) {
            float Ri[9], w[3];
            float pi[3];
            assert_int_equal(lslam3_particle_pose(f, i, pi, NULL, Ri), LSLAM_OK);
            float mnew[3];
            uint32_t idn = 0;
            assert_int_equal(lslam3_landmark_get(f, i, (uint16_t)(lslam3_landmark_count(f, i) - 1u), mnew, NULL, &idn), LSLAM_OK);
            assert_int_equal(idn, 99u);
            for (int a = 0; a < 3; a++) {
                const double want = pi[a] + Ri[3 * a] * znew[0] + Ri[3 * a + 1] * znew[1] + Ri[3 * a + 2] * znew[2];
                worst_new = fmax(worst_new, fabs(mnew[a] - want));
            }
            /* eta = log(R^T Ri): R^T Ri in the body frame */
            float M[9];
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++) M[3 * a + b] = R[a] * Ri[b] + R[3 + a] * Ri[3 + b] + R[6 + a] * Ri[6 + b];
            rot_dev(M, w);
            for (int a = 0; a < 3; a++) {
                sum[a] += w[a] - mu[a];
                for (int b = 0; b < 3; b++) sum2[a][b] += (w[a] - mu[a]) * (w[b] - mu[b]);
            }
            /* the landmark updated given the drawn deviation: theta - p = zw - J eta + e,
             * theta ~ N(m, P_l): m + P_l (P_l + R Q R^T)^-1 (zw - J eta - (m - p)) */
            float mi[3], Pi[6];
            uint32_t id = 0;
            assert_int_equal(lslam3_landmark_get(f, i, 0, mi, Pi, &id), LSLAM_OK);
            assert_int_equal(id, 1u);
            /* the drawn deviation exactly (the log map; rot_dev is its first order) */
            const double ct = fmin(1.0, fmax(-1.0, 0.5 * ((double)M[0] + M[4] + M[8] - 1.0)));
            const double th = acos(ct), sc = th < 1e-6 ? 1.0 : th / sin(th);
            const double we[3] = {sc * 0.5 * ((double)M[7] - M[5]), sc * 0.5 * ((double)M[2] - M[6]),
                                  sc * 0.5 * ((double)M[3] - M[1])};
            double r[3], TiR[3];
            for (int a = 0; a < 3; a++) {
                r[a] = zw[a] - (lm[a] - k_p0[a]);
                for (int b = 0; b < 3; b++) r[a] -= J[a][b] * we[b];
            }
            for (int a = 0; a < 3; a++) {
                TiR[a] = 0;
                for (int b = 0; b < 3; b++) TiR[a] += Ti[a][b] * r[b];
            }
            for (int a = 0; a < 3; a++) {
                double want = lm[a];
                for (int b = 0; b < 3; b++) want += Qd[a][b] * TiR[b];
                worst_lm = fmax(worst_lm, fabs(mi[a] - want));
            }
        }
    }
    print_message("  landmark mean against its posterior given the drawn deviation: worst %.2e m; a new one "
                  "against p + R_i z: %.2e m\n", worst_lm, worst_new);
    assert_true(worst_lm < 1e-5);
    assert_true(worst_new < 1e-5);
    const double N = (double)runs * prm.n_particles;
    for (int a = 0; a < 3; a++) {
        print_message("  axis %d: drawn mean - posterior %.2e (posterior sd %.2e), variance %.3e (posterior %.3e)\n", a,
                      sum[a] / N, sqrt(Sp[a][a]), sum2[a][a] / N, Sp[a][a]);
    }
    for (int a = 0; a < 3; a++) {
        assert_true(fabs(sum[a] / N) < 4.0 * sqrt(Sp[a][a] / N) + 1e-3);
        assert_true(fabs(sum2[a][a] / N / Sp[a][a] - 1.0) < 0.1);
    }
    /* the order of the draw (densekf.h): with one landmark the state augmented with the deviation
     * is the cheaper, with 13 the deviation drawn first from the stacked innovation */
    assert_int_equal(first, extra == 0 ? 0u : (uint32_t)(runs * prm.n_particles));
    free(f);
}

static void rotation_proposal_draws_from_the_posterior(void **state)
{
    (void)state;
    proposal_draws(0);
}

static void rotation_proposal_drawn_first_is_the_posterior(void **state)
{
    (void)state;
    proposal_draws(12);
}

/* max_updates (6-DoF, the shared association tail): of a scan's matched observations each
 * particle updates with the likeliest max_updates; the rest stay matched (no duplicate landmark),
 * do not update, and are counted in capped; a value beyond LSLAM3_MAX_OBS is refused. For every
 * variant; FastSLAM 1.0's independent landmark filters move exactly the updated ones */
static void max_updates_bounds_the_updates(void **state)
{
    (void)state;
    lslam3_filter_t *f = new_filter3();
    const uint32_t variants[4] = {LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_EXACT, LSLAM_FILTER_FASTSLAM1, LSLAM_FILTER_FASTSLAM2};
    const float lm[5][3] = {{3, 1, 0.5f}, {2.5f, -1, 0.2f}, {3.5f, 0.5f, -0.6f}, {2, 1.5f, 1}, {3, -1.5f, -0.3f}};
    for (int v = 0; v < 4; v++) {
        lslam3_params_t prm;
        lslam3_params_default(&prm);
        prm.kind = variants[v];
        prm.motion = LSLAM3_MOTION_RIGID;
        prm.n_particles = 3;
        prm.max_updates = 2;
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 9), LSLAM_OK);
        lslam3_point_t pts[5];
        for (int j = 0; j < 5; j++) {
            for (int c = 0; c < 3; c++) pts[j].z[c] = lm[j][c] - k_p0[c];
            const float Q[6] = {0.002f, 0.0f, 0.0f, 0.002f, 0.0f, 0.002f};
            memcpy(pts[j].Q, Q, sizeof(Q));
            pts[j].id = LSLAM_ID_UNKNOWN;
        }
        const float u[6] = {0, 0, 0, 0, 0, 0};
        assert_int_equal(lslam3_control(f, 0, u), LSLAM_OK);
        assert_int_equal(lslam3_observe_points(f, 0, pts, 5, NULL), LSLAM_OK);
        float before[3][5][3];
        for (uint16_t i = 0; i < 3; i++) {
            assert_int_equal(lslam3_landmark_count(f, i), 5);
            for (uint16_t j = 0; j < 5; j++) assert_int_equal(lslam3_landmark_get(f, i, j, before[i][j], NULL, NULL), LSLAM_OK);
        }
        for (int j = 0; j < 5; j++) pts[j].z[j % 3] += 0.01f * (float)(j + 1); /* residuals */
        const uint32_t updates0 = f->cnt.updates;
        assert_int_equal(lslam3_control(f, 100000, u), LSLAM_OK);
        assert_int_equal(lslam3_observe_points(f, 100000, pts, 5, NULL), LSLAM_OK);
        assert_int_equal(f->cnt.capped, 3u * 3u);
        assert_int_equal(f->cnt.updates - updates0, 3u * 2u);
        for (uint16_t i = 0; i < 3; i++) {
            assert_int_equal(lslam3_landmark_count(f, i), 5); /* no duplicates of the unused ones */
            int moved = 0;
            for (uint16_t j = 0; j < 5; j++) {
                float m[3];
                assert_int_equal(lslam3_landmark_get(f, i, j, m, NULL, NULL), LSLAM_OK);
                moved += m[0] != before[i][j][0] || m[1] != before[i][j][1] || m[2] != before[i][j][2];
            }
            if (variants[v] == LSLAM_FILTER_FASTSLAM1) {
                assert_int_equal(moved, 2);
            } else {
                assert_true(moved >= 2);
            }
        }
        prm.max_updates = LSLAM3_MAX_OBS + 1;
        assert_int_equal(lslam3_init(f, &prm, k_p0, k_R0, 9), LSLAM_ERR_CONFIG);
    }
    free(f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_landmark_started_without_a_slot_keeps_its_marginal),
        cmocka_unit_test(a_full_dense_filter_is_counted),
        cmocka_unit_test(a_reentry_without_a_slot_weighs_as_ignored),
        cmocka_unit_test(bounded_with_room_is_exact),
        cmocka_unit_test(freezing_keeps_the_marginal),
        cmocka_unit_test(reentry_from_a_known_pose_does_not_inflate),
        cmocka_unit_test(reentry_is_conservative),
        cmocka_unit_test(rotation_proposal_draws_from_the_posterior),
        cmocka_unit_test(rotation_proposal_drawn_first_is_the_posterior),
        cmocka_unit_test(max_updates_bounds_the_updates),
    };
    return cmocka_run_group_tests_name("dense3", tests, NULL, NULL);
}
