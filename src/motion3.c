/* The motion of a 6-DoF particle between scans (internal3.h), every variant's: the held control
 * read through the vehicle's model (model3.c), the translation over an interval given the
 * rotation, the pose Gaussian of the measured controls (FastSLAM 2.0's pose, L-SLAM's position
 * with its rotation deviation) and the motion model's draw. docs/algorithm.md section 10. O(1)
 * per call. */
#include <string.h>

#include "internal3.h"
#include "lslam/model3.h"

/* the held control as body velocity vb, its noise sv and the measured body rates wm */
void lslam3_controls(const lslam3_filter_t *f, float vb[3], float sv[3], float wm[3])
{
    const lslam3_params_t *prm = &f->prm;
    const float *u = f->u;
    if (prm->motion == LSLAM3_MOTION_AIRPLANE) {
        vb[0] = u[0];
        vb[1] = vb[2] = 0.0f;
        sv[0] = prm->sigma_v_mps[0];
        sv[1] = sv[2] = 0.0f;
        wm[0] = u[1];
        wm[1] = u[2];
        wm[2] = 0.0f;
    } else {
        for (int i = 0; i < 3; i++) {
            vb[i] = u[i];
            sv[i] = prm->sigma_v_mps[i];
            wm[i] = u[3 + i];
        }
    }
}

/* R turned by the body rates w over dt with the vehicle's model */
void lslam3_turn(const lslam3_filter_t *f, float R[9], const float w[3], float dt)
{
    float none[3] = {0.0f, 0.0f, 0.0f};
    const float zero[3] = {0.0f, 0.0f, 0.0f};
    if (f->prm.motion == LSLAM3_MOTION_AIRPLANE) {
        (void)lslam_airplane_step(none, R, 0.0f, w[0], w[1], dt);
    } else {
        (void)lslam_rigid_step(none, R, zero, w, dt);
    }
}

/* the translation over dt from rotation R: the midpoint rotation Rm (R turned by the measured
 * rates over dt / 2 with the same model: second order, where the start's rotation would bias
 * every turn), the mean dt Rm v with the measured velocity, and its covariance
 * Q = dt^2 Rm (Sv + [v]x A [v]x^T) Rm^T: the velocity noise Sv = diag(sv^2) (the airplane: the
 * speed's along e_x) and the midpoint rotation's error A = diag(sw^2) dt^2 / 4 (the rate noise over
 * dt / 2) turning the velocity */
void lslam3_translation(const lslam3_filter_t *f, const float R[9], float dt, float Rm[9], float dp[3], float Q[6])
{
    const lslam3_params_t *prm = &f->prm;
    float vb[3];
    float sv[3];
    float wm[3];
    lslam3_controls(f, vb, sv, wm);
    memcpy(Rm, R, 9 * sizeof(float));
    lslam3_turn(f, Rm, wm, 0.5f * dt);
    const float h2 = 0.25f * dt * dt;
    const float a0 = h2 * prm->sigma_w_rps[0] * prm->sigma_w_rps[0];
    const float a1 = h2 * prm->sigma_w_rps[1] * prm->sigma_w_rps[1];
    const float a2 = prm->motion == LSLAM3_MOTION_AIRPLANE ? 0.0f : h2 * prm->sigma_w_rps[2] * prm->sigma_w_rps[2];
    const float x = vb[0], y = vb[1], z = vb[2];
    const float d2 = dt * dt;
    const float Sv[6] = {d2 * (sv[0] * sv[0] + a1 * z * z + a2 * y * y), -d2 * a2 * x * y, -d2 * a1 * x * z,
                         d2 * (sv[1] * sv[1] + a0 * z * z + a2 * x * x), -d2 * a0 * y * z,
                         d2 * (sv[2] * sv[2] + a0 * y * y + a1 * x * x)};
    sym3_sandwich(Rm, Sv, Q);
    mat3_vec(Rm, vb, dp);
    for (int c = 0; c < 3; c++) {
        dp[c] *= dt;
    }
}

/* [a]x */
void lslam3_skew(const float a[3], float K[9])
{
    const float k[9] = {0.0f, -a[2], a[1], a[2], 0.0f, -a[0], -a[1], a[0], 0.0f};
    memcpy(K, k, sizeof(k));
}

/* a pose Gaussian over dt: the mean (p, R) with the measured controls, the covariance S over
 * [dp, dtheta] (full 6 x 6) <- Phi S Phi^T + noise with Phi = [[I, -dt R [Rh v]x], [0, dR^T]] (Rh
 * the half turn, dR the whole, in the body frame) and the noise blockdiag(Q, dt^2 diag(sw^2)):
 * FastSLAM 2.0's pose, and L-SLAM's position with its rotation deviation (rotation proposal) */
void lslam3_gauss_motion(lslam3_filter_t *f, lslam3_particle_t *pt, float dt, float S[6][6])
{
    const lslam3_params_t *prm = &f->prm;
    float vb[3];
    float sv[3];
    float wm[3];
    lslam3_controls(f, vb, sv, wm);
    float Rm[9];
    float dp[3];
    float Q[6];
    lslam3_translation(f, pt->R, dt, Rm, dp, Q);
    float R0[9];
    memcpy(R0, pt->R, sizeof(R0));
    lslam3_turn(f, pt->R, wm, dt);
    for (int c = 0; c < 3; c++) {
        pt->x[c] += dp[c];
    }
    /* B = -dt R0 [Rh v]x, Rh v = R0^T Rm v; D = dR^T = R^T R0 */
    float mv[3];
    mat3_vec(Rm, vb, mv);
    float hv[3];
    mat3_tvec(R0, mv, hv);
    float K[9];
    lslam3_skew(hv, K);
    float B[9];
    mat3_mul(R0, K, B);
    for (int i = 0; i < 9; i++) {
        B[i] *= -dt;
    }
    float D[9];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            D[3 * i + j] = pt->R[i] * R0[j] + pt->R[3 + i] * R0[3 + j] + pt->R[6 + i] * R0[6 + j];
        }
    }
    /* T = Phi S: rows 0..2 = S_p. + B S_theta., rows 3..5 = D S_theta. */
    float T[6][6];
    for (int j = 0; j < 6; j++) {
        for (int i = 0; i < 3; i++) {
            float a = S[i][j];
            float d = 0.0f;
            for (int k = 0; k < 3; k++) {
                a += B[3 * i + k] * S[3 + k][j];
                d += D[3 * i + k] * S[3 + k][j];
            }
            T[i][j] = a;
            T[3 + i][j] = d;
        }
    }
    /* Phi S Phi^T = T Phi^T: columns 0..2 = T_.p + T_.theta B^T, 3..5 = T_.theta D^T */
    float U[6][6];
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < 3; j++) {
            float a = T[i][j];
            float d = 0.0f;
            for (int k = 0; k < 3; k++) {
                a += T[i][3 + k] * B[3 * j + k];
                d += T[i][3 + k] * D[3 * j + k];
            }
            U[i][j] = a;
            U[i][3 + j] = d;
        }
    }
    for (int c = 0; c < 3; c++) {
        for (int d = 0; d < 3; d++) {
            U[c][d] += Q[c <= d ? lslam_sym_index(3, c, d) : lslam_sym_index(3, d, c)];
        }
        const float sw = prm->motion == LSLAM3_MOTION_AIRPLANE && c == 2 ? 0.0f : prm->sigma_w_rps[c];
        U[3 + c][3 + c] += dt * dt * sw * sw;
    }
    /* one draw e of the rates' noise turns both the rotation (by dt e) and, through the midpoint
     * rotation, the translation (by -dt Rm [v]x (dt / 2) e): their covariance is
     * -dt^3 / 2 Rm [v]x diag(sw^2) (docs/algorithm.md 10a) */
    float Kv[9];
    lslam3_skew(vb, Kv);
    float RK[9];
    mat3_mul(Rm, Kv, RK);
    for (int c = 0; c < 3; c++) {
        for (int d = 0; d < 3; d++) {
            const float sw = prm->motion == LSLAM3_MOTION_AIRPLANE && d == 2 ? 0.0f : prm->sigma_w_rps[d];
            const float x = -0.5f * dt * dt * dt * RK[3 * c + d] * sw * sw;
            U[c][3 + d] += x;
            U[3 + d][c] += x;
        }
    }
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < 6; j++) {
            S[i][j] = 0.5f * (U[i][j] + U[j][i]);
        }
        /* Phi S Phi^T in float can round a variance that is ~0 (no noise across the motion) to
         * a negative denormal (found by fuzz_ingest3): 0 is its floor, as after a scan */
        if (S[i][i] < 0.0f) {
            S[i][i] = 0.0f;
            f->cnt.psd_repairs++;
        }
    }
}

/* the motion model's draw (eq. 33): the measured rates plus noise (the airplane's two, the rigid
 * body's three), the mean translation from the rotation at the interval's start turned half way
 * (lslam3_translation) added to the position; the caller keeps its covariance Q (L-SLAM) or draws
 * from it (FastSLAM 1.0), then turns the rotation by w */
void lslam3_sampled_step(lslam3_filter_t *f, lslam3_particle_t *pt, float dt, float Q[6], float w[3])
{
    const lslam3_params_t *prm = &f->prm;
    float vb[3];
    float sv[3];
    lslam3_controls(f, vb, sv, w);
    const int nw = prm->motion == LSLAM3_MOTION_AIRPLANE ? 2 : 3;
    for (int i = 0; i < nw; i++) {
        w[i] += prm->sigma_w_rps[i] * lslam_rng_normal(&f->rng);
    }
    float Rm[9];
    float dp[3];
    lslam3_translation(f, pt->R, dt, Rm, dp, Q);
    for (int c = 0; c < 3; c++) {
        pt->x[c] += dp[c];
    }
}
