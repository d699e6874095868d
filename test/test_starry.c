/* The Starry Night reader (tools/starry.c): the stereo triangulation against the camera model it
 * inverts, malformed files refused with FILE:LINE on a miniature data root the test writes, and
 * on the real data (skipped when absent) the conventions proven - each triangulated point, moved
 * into the world with the Vicon pose, lands on its surveyed landmark - and a 6-DoF run with a
 * stated bound. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#include "conf.h"
#include "starry.h"
#include "tmpdir.h"

static starry_cam_t test_cam(void)
{
    starry_cam_t c;
    memset(&c, 0, sizeof(c));
    c.fu = 480;
    c.fv = 470;
    c.cu = 320;
    c.cv = 240;
    c.b = 0.24;
    /* camera z ahead = vehicle x, camera x right = vehicle -y, camera y down = vehicle -z */
    const double C[9] = {0, -1, 0, 0, 0, -1, 1, 0, 0};
    memcpy(c.C_c_v, C, sizeof(C));
    c.rho[0] = 0.1;
    c.rho[1] = -0.05;
    c.rho[2] = 0.02;
    const double y[4] = {4, 9, 5, 8};
    memcpy(c.y_var, y, sizeof(y));
    return c;
}

/* the camera model the triangulation inverts: vehicle point -> pixels */
static void project(const starry_cam_t *c, const double pv[3], double px[4])
{
    double pc[3];
    for (int i = 0; i < 3; i++) {
        pc[i] = 0;
        for (int k = 0; k < 3; k++) pc[i] += c->C_c_v[3 * i + k] * (pv[k] - c->rho[k]);
    }
    px[0] = c->fu * pc[0] / pc[2] + c->cu;
    px[1] = c->fv * pc[1] / pc[2] + c->cv;
    px[2] = c->fu * (pc[0] - c->b) / pc[2] + c->cu;
    px[3] = px[1];
}

static void triangulation_inverts_the_stereo_model(void **state)
{
    (void)state;
    const starry_cam_t c = test_cam();
    const double pv[3] = {2.5, 0.4, -0.3};
    double px[4];
    project(&c, pv, px);
    float z[3], Q[6];
    assert_int_equal(starry_triangulate(&c, px, z, Q), 0);
    for (int i = 0; i < 3; i++) assert_float_equal(z[i], pv[i], 1e-5);
    /* the covariance is J diag(y_var) J^T with J by central differences of the triangulation */
    double J[3][4];
    for (int k = 0; k < 4; k++) {
        double a[4], b[4];
        memcpy(a, px, sizeof(a));
        memcpy(b, px, sizeof(b));
        a[k] += 1e-3;
        b[k] -= 1e-3;
        float za[3], zb[3], q[6];
        starry_triangulate(&c, a, za, q);
        starry_triangulate(&c, b, zb, q);
        for (int i = 0; i < 3; i++) J[i][k] = ((double)za[i] - zb[i]) / 2e-3;
    }
    const int idx[6][2] = {{0, 0}, {0, 1}, {0, 2}, {1, 1}, {1, 2}, {2, 2}};
    for (int q = 0; q < 6; q++) {
        double want = 0;
        for (int k = 0; k < 4; k++) want += J[idx[q][0]][k] * c.y_var[k] * J[idx[q][1]][k];
        assert_true(fabs(Q[q] - want) < 0.02 * sqrt(fabs((double)Q[0] * Q[3])) + 1e-9);
    }
    /* depth is the uncertain direction: vehicle x */
    assert_true(Q[0] > 10 * Q[3] && Q[0] > 10 * Q[5]);
    /* no disparity, no point */
    px[2] = px[0];
    assert_int_equal(starry_triangulate(&c, px, z, Q), -1);
}

static const char *k_params =
    "fu 480\nfv 470\ncu 320\ncv 240\nb 0.24\nC_c_v(row-major) 0 -1 0 0 0 -1 1 0 0\nrho_v_c_v 0.1 -0.05 0.02\n"
    "w_var 0.01 0.01 0.01\nv_var 0.001 0.001 0.001\ny_var 4 9 5 8\n";

/* a miniature data root: two steps, one landmark; then each file broken in turn */
static void expect(const char *params, const char *gt, const char *imu, const char *lm, const char *obs,
                   const char *needle)
{
    char dir[512];
    snprintf(dir, sizeof(dir), "%s/utias_aer1513", g_dir);
    mkdir(dir, 0777);
    snprintf(dir, sizeof(dir), "%s/utias_aer1513/text", g_dir);
    mkdir(dir, 0777);
    tmpdir_write(dir, "ds3_params.txt", params);
    tmpdir_write(dir, "ds3_groundtruth.txt", gt);
    tmpdir_write(dir, "ds3_imu_speeds.txt", imu);
    tmpdir_write(dir, "ds3_landmarks.txt", lm);
    tmpdir_write(dir, "ds3_stereo_obs.txt", obs);
    starry_t s;
    char err[1024] = "";
    const int rc = starry_read(g_dir, &s, err, sizeof(err));
    if (needle == NULL) {
        if (rc != 0) print_error("unexpected: %s\n", err);
        assert_int_equal(rc, 0);
        assert_int_equal(s.d.n, 2);
        assert_int_equal(s.d.n_obs, 1);
        assert_int_equal(s.d.count[1], 1);
        starry_free(&s);
        return;
    }
    assert_int_not_equal(rc, 0);
    if (strstr(err, needle) == NULL) {
        print_error("error '%s' does not contain '%s'\n", err, needle);
        fail();
    }
    assert_null(s.d.t_us); /* nothing half-read is handed out */
}

static void malformed_files_name_file_and_line(void **state)
{
    (void)state;
    const char *gt = "1 0.0 0 0 0 0 0 0\n2 0.05 0 0 0.01 0.02 0 0\n";
    const char *imu = "1 0.0 0 0 0.1 0.4 0 0\n2 0.05 0 0 0.1 0.4 0 0\n";
    const char *lm = "1 2.0 0.1 0\n";
    const char *obs = "2 0.05 1 350 250 300 250\n";
    expect(k_params, gt, imu, lm, obs, NULL);
    expect("fu 480\n", gt, imu, lm, obs, "ds3_params.txt: a key is missing");
    expect("fu 480 7\n", gt, imu, lm, obs, "ds3_params.txt:1: wrong count");
    expect(k_params, "1 0.0 0 0 0 0 0 0\n3 0.05 0 0 0 0 0 0\n", imu, lm, obs, "ds3_groundtruth.txt:2: steps must be");
    expect(k_params, "1 0.0 0 0 0 0 0 0\n2 0.0 0 0 0 0 0 0\n", imu, lm, obs, "ds3_groundtruth.txt:2: time must increase");
    expect(k_params, gt, "1 0.0 0 0 0.1 0.4 0 nan\n", lm, obs, "ds3_imu_speeds.txt:1:");
    expect(k_params, gt, "1 0.0 0 0 0.1 0.4 0 0\n", lm, obs, "ds3_imu_speeds.txt: 1 steps, the ground truth has 2");
    expect(k_params, gt, imu, lm, "2 0.05 2 350 250 300 250\n", "ds3_stereo_obs.txt:1: expected 'k t j ul vl ur vr'");
    expect(k_params, gt, imu, lm, "2 0.05 1 350 250 300 250\n1 0.0 1 350 250 300 250\n",
           "ds3_stereo_obs.txt:2: observations must be in step order");
    /* a point without disparity is refused and counted, not fatal */
    char dir[512];
    snprintf(dir, sizeof(dir), "%s/utias_aer1513/text", g_dir);
    tmpdir_write(dir, "ds3_stereo_obs.txt", "2 0.05 1 350 250 350 250\n");
    starry_t s;
    char err[256];
    assert_int_equal(starry_read(g_dir, &s, err, sizeof(err)), 0);
    assert_int_equal(s.d.n_obs, 0);
    assert_int_equal(s.refused, 1);
    starry_free(&s);
    assert_int_not_equal(starry_read("/nonexistent", &s, err, sizeof(err)), 0);
    assert_non_null(strstr(err, "ds3_params.txt"));
}

static int cmp(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int have_data(starry_t *s)
{
    char err[1024];
    if (starry_read(conf_data_root(), s, err, sizeof(err)) != 0) {
        printf("skip: %s\n", err);
        return 0;
    }
    return 1;
}

/* every triangulated point, into the world with the Vicon pose (p + R z), lands on its surveyed
 * landmark: the reader's conventions (the axis-angle's sign, C_c_v's direction, the frames) are
 * right. The stereo noise (3-11 px) at 1-3 m gives a few centimetres: median below 0.1 m */
static void points_land_on_their_landmarks(void **state)
{
    (void)state;
    starry_t s;
    if (!have_data(&s)) skip();
    assert_int_equal(s.d.n, 1900);
    assert_int_equal(s.d.n_lm, 20);
    assert_true(s.d.n_obs > 9000);
    double *e = malloc(s.d.n_obs * sizeof(double));
    size_t m = 0;
    for (size_t k = 0; k < s.d.n; k++) {
        for (uint16_t i = 0; i < s.d.count[k]; i++) {
            const lslam3_point_t *o = &s.d.pts[s.d.first[k] + i];
            double w[3];
            for (int r = 0; r < 3; r++) {
                w[r] = s.d.p[k][r];
                for (int c = 0; c < 3; c++) w[r] += s.d.R[k][3 * r + c] * o->z[c];
            }
            const double *L = s.d.lm[o->id - 1];
            e[m++] = sqrt(pow(w[0] - L[0], 2) + pow(w[1] - L[1], 2) + pow(w[2] - L[2], 2));
        }
    }
    qsort(e, m, sizeof(double), cmp);
    print_message("  %zu points: distance to their landmark median %.3f m, 90 %% %.3f m\n", m, e[m / 2],
                  e[(size_t)(0.9 * (double)m)]);
    assert_true(e[m / 2] < 0.1);
    free(e);
    starry_free(&s);
}

/* the share of the points (the head frame) inside the view prm gives, its angles about its
 * centre direction (docs/algorithm.md: v = Ry(pitch) Rz(yaw)^T b) and its depth */
static double share_in_view(const starry_t *s, const lslam3_params_t *prm)
{
    const double cy = cos(prm->view_yaw_rad), sy = sin(prm->view_yaw_rad);
    const double cp = cos(prm->view_pitch_rad), sp = sin(prm->view_pitch_rad);
    size_t in = 0;
    for (size_t i = 0; i < s->d.n_obs; i++) {
        const float *b = s->d.pts[i].z;
        const double u = cy * b[0] + sy * b[1];
        const double v[3] = {cp * u + sp * b[2], cy * b[1] - sy * b[0], cp * b[2] - sp * u};
        const double r = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        const double az = atan2(v[1], v[0]), el = atan2(v[2], hypot(v[0], v[1]));
        in += r < prm->view_range_m && fabs(az) < 0.5 * prm->view_az_rad && fabs(el) < 0.5 * prm->view_el_rad;
    }
    return (double)in / (double)s->d.n_obs;
}

/* the dataset's settings from its calibration alone (no data files): the camera's view - the
 * image's angles 2 atan(cu / fu) x 2 atan(cv / fv) about the optical axis, C_c_v's third row, as
 * the view's yaw and pitch - and the real-data rule (new 30, promote 3, delete after 5 misses).
 * A camera looking backwards and 30 deg up, the principal point off centre (cu != fu) */
static void the_settings_come_from_the_calibration(void **state)
{
    (void)state;
    starry_t s;
    memset(&s, 0, sizeof(s));
    s.cam.fu = 500.0;
    s.cam.fv = 400.0;
    s.cam.cu = 320.0;
    s.cam.cv = 240.0;
    const double c30 = cos(M_PI / 6.0), s30 = sin(M_PI / 6.0);
    const double C[9] = {0.0, -1.0, 0.0, s30, 0.0, c30, -c30, 0.0, s30}; /* rows: the camera's x, y, z */
    memcpy(s.cam.C_c_v, C, sizeof(C));
    for (int i = 0; i < 3; i++) s.v_var[i] = s.w_var[i] = 0.01;
    lslam3_params_t prm;
    starry_params(&s, &prm);
    assert_int_equal(lslam3_params_check(&prm, NULL), LSLAM_OK);
    const double cy = cos(prm.view_yaw_rad), sy = sin(prm.view_yaw_rad);
    const double cp = cos(prm.view_pitch_rad), sp = sin(prm.view_pitch_rad);
    assert_float_equal(cp * cy, C[6], 1e-6); /* the view's centre is the optical axis */
    assert_float_equal(cp * sy, C[7], 1e-6);
    assert_float_equal(sp, C[8], 1e-6);
    assert_float_equal(prm.view_az_rad, 2.0 * atan(320.0 / 500.0), 1e-6);
    assert_float_equal(prm.view_el_rad, 2.0 * atan(240.0 / 400.0), 1e-6);
    assert_float_equal(prm.view_range_m, 2.0, 0);
    assert_float_equal(prm.view_margin_m, 0.1, 1e-7);
    assert_float_equal(prm.new_chi2, 30.0, 0);
    assert_float_equal(prm.gate_chi2, 14.16, 1e-5);
    assert_int_equal(prm.promote_hits, 3);
    assert_int_equal(prm.delete_misses, 5);
    assert_int_equal(prm.motion, LSLAM3_MOTION_RIGID);
    assert_float_equal(prm.sigma_w_rps[2], 0.1, 1e-6);
}

/* the dataset's camera view (for --delete-misses, --weigh-misses): the image's angles about the
 * optical axis, which points along the head's -x; nearly every stereo point lies in it (the
 * depth's 95 % within its 2 m), none in the same view looking along +x */
static void the_camera_view_holds_what_it_sees(void **state)
{
    (void)state;
    starry_t s;
    if (!have_data(&s)) skip();
    lslam3_params_t prm;
    starry_params(&s, &prm);
    assert_int_equal(lslam3_params_check(&prm, NULL), LSLAM_OK);
    assert_true(fabs(fabs((double)prm.view_yaw_rad) - M_PI) < 0.01 && fabsf(prm.view_pitch_rad) < 0.01f);
    assert_float_equal(prm.view_az_rad, 2.0 * atan(s.cam.cu / s.cam.fu), 1e-6);
    assert_float_equal(prm.view_el_rad, 2.0 * atan(s.cam.cv / s.cam.fv), 1e-6);
    const double in = share_in_view(&s, &prm);
    prm.view_yaw_rad = 0.0f;
    const double ahead = share_in_view(&s, &prm);
    print_message("  %.3f of the points in the camera's view, %.3f in it turned ahead\n", in, ahead);
    assert_true(in > 0.9 && ahead < 0.01);
    starry_free(&s);
}

/* the 6-DoF L-SLAM (exact, known association, 10 particles, seed 1) against Vicon: measured
 * 0.170 m and 14.1 deg mean error, dead reckoning 1.187 m and 26.6 deg; bounds about 1.5x */
static void six_dof_run_beats_dead_reckoning(void **state)
{
    (void)state;
    starry_t s;
    if (!have_data(&s)) skip();
    drive3_result_t r;
    char err[256];
    assert_int_equal(starry_run(&s, 10, 1, 1, NULL, &r, err, sizeof(err)), 0);
    print_message("  position %.3f m (dead reckoning %.3f m), rotation %.2f deg (%.2f deg)\n", r.pos_err_mean,
                  r.dr_pos_err_mean, r.rot_err_mean_deg, r.dr_rot_err_mean_deg);
    assert_int_equal(r.steps, 1900);
    assert_int_equal(r.landmarks, 20);
    /* the default filter (bounded, rotation proposal) with the dataset's settings (the real-data
     * rule; 0.046 m, 4.8 deg at seed 1, 0.052 m and 5.2 deg without the rule); the motion
     * model's rotation draws alone gave 0.24 m, 13 deg */
    assert_true(r.pos_err_mean < 0.15 && r.pos_err_mean < 0.2 * r.dr_pos_err_mean);
    assert_true(r.rot_err_mean_deg < 12.0 && r.rot_err_mean_deg < 0.5 * r.dr_rot_err_mean_deg);
    starry_free(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(triangulation_inverts_the_stereo_model),
        cmocka_unit_test_setup_teardown(malformed_files_name_file_and_line, tmpdir_setup, tmpdir_teardown),
        cmocka_unit_test(points_land_on_their_landmarks),
        cmocka_unit_test(the_settings_come_from_the_calibration),
        cmocka_unit_test(the_camera_view_holds_what_it_sees),
        cmocka_unit_test(six_dof_run_beats_dead_reckoning),
    };
    return cmocka_run_group_tests_name("starry", tests, NULL, NULL);
}
