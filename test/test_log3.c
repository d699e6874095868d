/* The 6-DoF log format (tools/log3.c, docs/log-format.md): a simulated drive written and read
 * back is the same drive to the bit (controls, scans, truth, map, the loop's step) and runs to the
 * same trajectory; a point-observation log likewise; a log without truth files reads with
 * has_truth 0; every malformed line is refused with FILE:LINE and nothing is returned. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "log3.h"
#include "sim3.h"
#include "tmpdir.h"

static void same_drive(const drive3_t *a, const drive3_t *b)
{
    assert_int_equal(a->motion, b->motion);
    assert_int_equal(a->n, b->n);
    assert_int_equal(a->n_obs, b->n_obs);
    assert_int_equal(a->loop_step, b->loop_step);
    assert_memory_equal(a->t_us, b->t_us, a->n * sizeof(*a->t_us));
    assert_memory_equal(a->u, b->u, a->n * sizeof(*a->u));
    assert_memory_equal(a->count, b->count, a->n * sizeof(*a->count));
    assert_memory_equal(a->first, b->first, a->n * sizeof(*a->first));
    if (a->sph != NULL) {
        assert_non_null(b->sph);
        assert_memory_equal(a->sph, b->sph, a->n_obs * sizeof(*a->sph));
    } else {
        assert_non_null(b->pts);
        assert_memory_equal(a->pts, b->pts, a->n_obs * sizeof(*a->pts));
    }
    assert_int_equal(b->has_truth, 1);
    assert_memory_equal(a->p, b->p, a->n * sizeof(*a->p));
    assert_memory_equal(a->R, b->R, a->n * sizeof(*a->R));
    assert_int_equal(a->n_lm, b->n_lm);
    assert_memory_equal(a->lm, b->lm, a->n_lm * sizeof(*a->lm));
}

static void simulated_drive_round_trips(void **state)
{
    (void)state;
    drive3_t d, e;
    sim3_config_t c;
    sim3_info_t in;
    char err[512];
    assert_int_equal(sim3_make("3d-loop32", 5, &d, &c, &in, err, sizeof(err)), 0);
    log3_meta_t m;
    memset(&m, 0, sizeof(m));
    snprintf(m.scenario, sizeof(m.scenario), "3d-loop32");
    m.seed = 5;
    m.sigma_v[0] = 0.05f;
    m.sigma_w[0] = m.sigma_w[1] = 0.0174533f;
    m.sigma_range = 0.1f;
    m.sigma_az = m.sigma_el = 0.0523599f;
    m.max_range = 4.0f;
    assert_int_equal(log3_write_dir(&d, &m, g_dir), 0);
    assert_true(log3_is(g_dir));
    log3_meta_t m2;
    assert_int_equal(log3_read_dir(&e, &m2, g_dir, err, sizeof(err)), 0);
    same_drive(&d, &e);
    assert_string_equal(m2.scenario, "3d-loop32");
    assert_true(m2.seed == 5 && m2.sigma_v[0] == m.sigma_v[0] && m2.sigma_az == m.sigma_az && m2.max_range == 4.0f);
    /* no view written, none read: the filter's negative evidence has no view */
    assert_true(m2.view_az == 0.0f && m2.view_el == 0.0f);
    lslam3_params_t prm;
    log3_params(&e, &m2, &prm);
    assert_true(prm.view_range_m == 0.0f);
    drive3_free(&e);
    /* the view written and read ('# view AZ EL' in degrees), given to the filter with the
     * sensor's range; a simulation's impairments written as a comment */
    m.view_az = (float)(120.0 * M_PI / 180.0);
    m.view_el = (float)(90.0 * M_PI / 180.0);
    snprintf(m.impairments, sizeof(m.impairments), "clutter 1 p_detect 0.85 outliers 0.03,6");
    assert_int_equal(log3_write_dir(&d, &m, g_dir), 0);
    assert_int_equal(log3_read_dir(&e, &m2, g_dir, err, sizeof(err)), 0);
    assert_true(fabsf(m2.view_az - m.view_az) < 1e-6f && fabsf(m2.view_el - m.view_el) < 1e-6f);
    log3_params(&e, &m2, &prm);
    assert_true(prm.view_range_m == 4.0f && prm.view_az_rad == m2.view_az && prm.view_el_rad == m2.view_el);
    assert_true(m2.view_yaw == 0.0f && m2.view_pitch == 0.0f && prm.view_yaw_rad == 0.0f && prm.view_pitch_rad == 0.0f);
    /* a view centred elsewhere ('# view AZ EL YAW PITCH'): its direction read back and given to
     * the filter */
    m.view_yaw = (float)(-150.0 * M_PI / 180.0);
    m.view_pitch = (float)(20.0 * M_PI / 180.0);
    assert_int_equal(log3_write_dir(&d, &m, g_dir), 0);
    drive3_free(&e);
    assert_int_equal(log3_read_dir(&e, &m2, g_dir, err, sizeof(err)), 0);
    assert_true(fabsf(m2.view_yaw - m.view_yaw) < 1e-6f && fabsf(m2.view_pitch - m.view_pitch) < 1e-6f);
    log3_params(&e, &m2, &prm);
    assert_true(prm.view_yaw_rad == m2.view_yaw && prm.view_pitch_rad == m2.view_pitch);
    m.view_yaw = (float)M_PI; /* a yaw alone (pitch 0) is written too; the float bounds (float pi
                                 is 180.000005 deg, a full turn 360.00001) read back, the filter's
                                 check passing them */
    m.view_pitch = 0.0f;
    m.view_az = (float)(2.0 * M_PI);
    assert_int_equal(log3_write_dir(&d, &m, g_dir), 0);
    drive3_free(&e);
    assert_int_equal(log3_read_dir(&e, &m2, g_dir, err, sizeof(err)), 0);
    assert_true(m2.view_yaw == m.view_yaw && m2.view_pitch == 0.0f && m2.view_az == m.view_az);
    log3_params(&e, &m2, &prm);
    assert_int_equal(lslam3_params_check(&prm, NULL), LSLAM_OK);
    m.view_az = (float)(120.0 * M_PI / 180.0);
    m.view_yaw = m.view_pitch = 0.0f;
    assert_int_equal(log3_write_dir(&d, &m, g_dir), 0);
    drive3_free(&e);
    assert_int_equal(log3_read_dir(&e, &m2, g_dir, err, sizeof(err)), 0);
    log3_params(&e, &m2, &prm);
    char lp[600];
    snprintf(lp, sizeof(lp), "%s/log.txt", g_dir);
    FILE *lf = fopen(lp, "r");
    assert_non_null(lf);
    char line[256];
    int found = 0;
    while (fgets(line, sizeof(line), lf) != NULL && !found) {
        found = strcmp(line, "# impairments clutter 1 p_detect 0.85 outliers 0.03,6\n") == 0;
    }
    fclose(lf);
    assert_true(found);
    /* the same run from both */
    prm.n_particles = 4;
    drive3_result_t ra, rb;
    assert_int_equal(drive3_run(&d, &prm, 3, NULL, &ra, err, sizeof(err)), 0);
    assert_int_equal(drive3_run(&e, &prm, 3, NULL, &rb, err, sizeof(err)), 0);
    assert_true(ra.pos_err_mean == rb.pos_err_mean && ra.loop_closure_error_m == rb.loop_closure_error_m);
    drive3_free(&e);
    /* without the truth files: the drive alone, its start from the header */
    char p[600];
    snprintf(p, sizeof(p), "%s/truth.txt", g_dir);
    unlink(p);
    assert_int_equal(log3_read_dir(&e, &m2, g_dir, err, sizeof(err)), 0);
    assert_int_equal(e.has_truth, 0);
    assert_null(e.p);
    assert_int_equal(e.n, d.n);
    assert_true(e.start_R[0] == 1.0 && e.start_p[0] == 0.0);
    assert_int_equal(drive3_run(&e, &prm, 3, NULL, &rb, err, sizeof(err)), 0);
    assert_true(isnan(rb.pos_err_mean) && rb.steps == d.n);
    drive3_free(&e);
    drive3_free(&d);
}

static void point_log_round_trips(void **state)
{
    (void)state;
    drive3_t d, e;
    assert_int_equal(drive3_alloc(&d, 3, 1, 8, 1), 0);
    d.motion = LSLAM3_MOTION_RIGID;
    for (size_t k = 0; k < 3; k++) {
        d.t_us[k] = (int64_t)k * 50000 + 7;
        for (int i = 0; i < 6; i++) d.u[k][i] = 0.1f * (float)(i + 1) - 0.013f * (float)k;
        d.R[k][0] = d.R[k][4] = d.R[k][8] = 1.0;
        d.p[k][0] = 0.1 * (double)k;
    }
    lslam3_point_t o = {{1.5f, -0.25f, 0.125f}, {0.01f, 0.001f, 0.0f, 0.02f, 0.0f, 0.03f}, 4};
    assert_int_equal(drive3_push_point(&d, 1, &o), 0);
    o.id = LSLAM_ID_UNKNOWN;
    o.z[0] = 2.75f;
    assert_int_equal(drive3_push_point(&d, 1, &o), 0);
    assert_int_equal(drive3_push_point(&d, 2, &o), 0);
    d.lm[0][0] = 1.0;
    log3_meta_t m;
    memset(&m, 0, sizeof(m));
    snprintf(m.scenario, sizeof(m.scenario), "synthetic");
    for (int i = 0; i < 3; i++) m.sigma_v[i] = m.sigma_w[i] = 0.01f * (float)(i + 1);
    m.sigma_range = m.sigma_az = m.sigma_el = 1.0f;
    m.max_range = 20.0f;
    assert_int_equal(log3_write_dir(&d, &m, g_dir), 0);
    log3_meta_t m2;
    char err[512];
    assert_int_equal(log3_read_dir(&e, &m2, g_dir, err, sizeof(err)), 0);
    same_drive(&d, &e);
    assert_int_equal(e.pts[1].id, LSLAM_ID_UNKNOWN);
    drive3_free(&e);
    drive3_free(&d);
}

/* the firmware test image's drive file (drive3_write_events, docs/log-format.md "LSEV3"): read
 * back field by field as the image reads it, it is the drive and the parameters, for points and
 * for a spherical drive */
static void events_file_is_the_drive(void **state)
{
    (void)state;
    for (int points = 0; points < 2; points++) {
        drive3_t d;
        assert_int_equal(drive3_alloc(&d, 3, 1, 8, points), 0);
        d.motion = points ? LSLAM3_MOTION_RIGID : LSLAM3_MOTION_AIRPLANE;
        for (size_t k = 0; k < 3; k++) {
            d.t_us[k] = (int64_t)k * 50000 + 7;
            for (int i = 0; i < 6; i++) d.u[k][i] = 0.1f * (float)(i + 1) - 0.013f * (float)k;
            for (int i = 0; i < 9; i++) d.R[k][i] = (i % 4 == 0) ? 1.0 : 0.0;
            d.p[k][0] = 0.5 + (double)k;
            d.p[k][2] = -0.25;
        }
        lslam3_point_t o = {{1.5f, -0.25f, 0.125f}, {0.01f, 0.001f, 0.0f, 0.02f, 0.0f, 0.03f}, 4};
        lslam3_obs_t so = {2.5f, 0.25f, -0.125f, 4};
        for (int j = 0; j < 2; j++) {
            if (points) assert_int_equal(drive3_push_point(&d, 1, &o), 0);
            else assert_int_equal(drive3_push_sph(&d, 1, &so), 0);
            o.z[0] += 1.0f;
            so.range_m += 1.0f;
        }
        lslam3_params_t prm;
        lslam3_params_default(&prm);
        prm.sigma_v_mps[1] = 0.07f;
        prm.sigma_w_rps[2] = 0.03f;
        prm.new_chi2 = 20.0f;
        char path[600], err[512];
        snprintf(path, sizeof(path), "%s/drive3.bin", g_dir);
        assert_int_equal(drive3_write_events(&d, &prm, path, err, sizeof(err)), 0);
        FILE *fp = fopen(path, "rb");
        assert_non_null(fp);
        char magic[5];
        uint32_t head[2];
        float h[24];
        assert_int_equal(fread(magic, 1, 5, fp), 5);
        assert_memory_equal(magic, "LSEV3", 5);
        assert_int_equal(fread(head, 4, 2, fp), 2);
        assert_int_equal(head[0], d.motion);
        assert_int_equal(head[1], (uint32_t)points);
        assert_int_equal(fread(h, 4, 24, fp), 24);
        assert_true(h[0] == 0.5f && h[1] == 0.0f && h[2] == -0.25f && h[3] == 1.0f && h[7] == 1.0f && h[11] == 1.0f);
        assert_true(h[13] == 0.07f && h[17] == 0.03f && h[18] == prm.sigma_range_m && h[19] == prm.sigma_az_rad);
        assert_true(h[20] == prm.sigma_el_rad && h[21] == prm.max_obs_range_m && h[22] == prm.gate_chi2 && h[23] == 20.0f);
        for (size_t k = 0; k < 3; k++) {
            int64_t t;
            float u[6];
            uint16_t n;
            assert_int_equal(fread(&t, 8, 1, fp), 1);
            assert_int_equal(fread(u, 4, 6, fp), 6);
            assert_int_equal(fread(&n, 2, 1, fp), 1);
            assert_true(t == d.t_us[k]);
            assert_memory_equal(u, d.u[k], sizeof(u));
            assert_int_equal(n, d.count[k]);
            for (uint16_t j = 0; j < n; j++) {
                float v[9];
                const size_t m = points ? 9 : 3;
                assert_int_equal(fread(v, 4, m, fp), m);
                if (points) {
                    assert_memory_equal(v, d.pts[d.first[k] + j].z, 3 * sizeof(float));
                    assert_memory_equal(&v[3], d.pts[d.first[k] + j].Q, 6 * sizeof(float));
                } else {
                    const lslam3_obs_t *q = &d.sph[d.first[k] + j];
                    assert_true(v[0] == q->range_m && v[1] == q->az_rad && v[2] == q->el_rad);
                }
            }
        }
        assert_int_equal(fgetc(fp), EOF);
        fclose(fp);
        drive3_free(&d);
    }
}

/* a log.txt of a header and records, read: -1 and err naming log.txt:LINE and what */
static void refused(const char *body, int line, const char *what)
{
    tmpdir_write(g_dir, "log.txt", body);
    drive3_t d;
    log3_meta_t m;
    char err[512] = "";
    assert_int_equal(log3_read_dir(&d, &m, g_dir, err, sizeof(err)), -1);
    char want[64];
    snprintf(want, sizeof(want), "log.txt:%d: ", line);
    if (strstr(err, want) == NULL || strstr(err, what) == NULL) {
        print_error("got '%s', want '%s' and '%s'\n", err, want, what);
        fail();
    }
    assert_null(d.t_us); /* nothing half-read is handed out */
}

#define HDR "# lslam-log3 1\n# vehicle airplane\n# sensor spherical 4\n# noise 0.05 0 0 0.01 0.01 0 0.1 0.05 0.05\n" \
            "# start 0 0 0 1 0 0 0 1 0 0 0 1\n"

static void malformed_lines_name_file_and_line(void **state)
{
    (void)state;
    char p[600];
    snprintf(p, sizeof(p), "%s/truth.txt", g_dir);
    unlink(p);
    refused("# lslam-log 2\n", 1, "first line");
    refused("# lslam-log3 1\nU 0 0.5 0 0\n", 2, "before the header");
    refused("# lslam-log3 1\n# vehicle boat\n", 2, "vehicle");
    refused("# lslam-log3 1\n# vehicle airplane\n# vehicle rigid\n", 3, "vehicle");
    refused("# lslam-log3 1\n# vehicle airplane\n# sensor spherical -4\n", 3, "sensor");
    refused("# lslam-log3 1\n# vehicle airplane\n# sensor spherical 4\n# noise 0.05 0 0 0.01 0.01 0 0 0.05 0.05\n", 4,
            "noise");
    refused("# lslam-log3 1\n# vehicle airplane\n# sensor spherical 4\n# noise 1 2 3\n", 4, "noise");
    refused("# lslam-log3 1\n# vehicle airplane\n# sensor spherical 4\n# noise 0.05 0 0 0.01 0.01 0 0.1 0.05 0.05\n"
            "# start 0 0 0 1 0 0\n", 5, "start");
    refused(HDR "U 0 0.5 0\n", 6, "'U T_US v wx wy'");
    refused(HDR "U 0 0.5 0 0 9\n", 6, "'U T_US v wx wy'");
    refused(HDR "U 0 nan 0 0\n", 6, "'U T_US v wx wy'");
    refused(HDR "U 0 1e39 0 0\n", 6, "'U T_US v wx wy'");
    refused(HDR "U 10 0.5 0 0\nU 10 0.5 0 0\n", 7, "time must increase");
    refused(HDR "U 10 0.5 0 0\nO 11 1 2 0 0 -\n", 7, "same time");
    refused(HDR "U 10 0.5 0 0\nO 10 1 2 0 0 -\nO 10 0\n", 8, "one per step");
    refused(HDR "U 10 0.5 0 0\nO 10 2 2 0 0 -\n", 7, "'range az el id'");
    refused(HDR "U 10 0.5 0 0\nO 10 1 2 0 0 - 5\n", 7, "more values");
    refused(HDR "U 10 0.5 0 0\nO 10 99 2 0 0 -\n", 7, "number of observations");
    refused(HDR "U 10 0.5 0 0\nO 10 1 2 0 0 x\n", 7, "'range az el id'");
    refused(HDR "U 10 0.5 0 0\nP 10 0\n", 7, "no 'P' scans");
    refused(HDR "U 10 0.5 0 0\nX 10\n", 7, "unknown record");
    refused(HDR "U 10 0.5 0 0\n# vehicle rigid\n", 7, "after the first record");
    refused(HDR "# view 0 90\nU 10 0.5 0 0\n", 6, "'# view AZ_DEG EL_DEG [");
    refused(HDR "# view 120 181\nU 10 0.5 0 0\n", 6, "'# view AZ_DEG EL_DEG [");
    refused(HDR "# view 120\nU 10 0.5 0 0\n", 6, "'# view AZ_DEG EL_DEG [");
    refused(HDR "# view 120 90 181 0\nU 10 0.5 0 0\n", 6, "[YAW_DEG PITCH_DEG]'");
    refused(HDR "# view 120 90 10 -91\nU 10 0.5 0 0\n", 6, "[YAW_DEG PITCH_DEG]'");
    refused(HDR "# view 120 90 10\nU 10 0.5 0 0\n", 6, "[YAW_DEG PITCH_DEG]'");
    refused(HDR "# view 120 90 10 5 3\nU 10 0.5 0 0\n", 6, "[YAW_DEG PITCH_DEG]'");
    refused(HDR "# view 120 90 east up\nU 10 0.5 0 0\n", 6, "[YAW_DEG PITCH_DEG]'");   /* garbage */
    refused(HDR "# view 120 90 nan 0\nU 10 0.5 0 0\n", 6, "[YAW_DEG PITCH_DEG]'");     /* not finite */
    refused(HDR "# view 120 90 0 180\nU 10 0.5 0 0\n", 6, "[YAW_DEG PITCH_DEG]'");     /* swapped */
    refused(HDR "# view 120 90 180.01 0\nU 10 0.5 0 0\n", 6, "[YAW_DEG PITCH_DEG]'");  /* beyond a float's rounding */
    refused(HDR "# view\nU 10 0.5 0 0\n", 6, "'# view AZ_DEG EL_DEG [");               /* empty */
    refused(HDR "# view 120 90\n# view 120 90\nU 10 0.5 0 0\n", 7, "'# view AZ_DEG EL_DEG [");
    refused(HDR "U 10 0.5 0 0\n# view 120 90\n", 7, "'# view AZ_DEG EL_DEG [");
    refused(HDR, 5, "no control record");
    /* and a valid one, with a truth file that does not match its steps */
    tmpdir_write(g_dir, "log.txt", HDR "U 10 0.5 0 0\nO 10 1 2 0 0 3\nU 20 0.5 0 0\n");
    tmpdir_write(g_dir, "truth.txt", "10 0 0 0 1 0 0 0 1 0 0 0 1\n30 0 0 0 1 0 0 0 1 0 0 0 1\n");
    drive3_t d;
    log3_meta_t m;
    char err[512];
    assert_int_equal(log3_read_dir(&d, &m, g_dir, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "truth.txt:2: one truth line per step"));
    /* a truth one line short of the steps */
    tmpdir_write(g_dir, "truth.txt", "10 0 0 0 1 0 0 0 1 0 0 0 1\n");
    assert_int_equal(log3_read_dir(&d, &m, g_dir, err, sizeof(err)), -1);
    if (strstr(err, "truth.txt:2: fewer truth lines than steps") == NULL) fail_msg("refused with: %s", err);
    /* a log cut short of its truth: the log is named, not the truth */
    tmpdir_write(g_dir, "truth.txt", "10 0 0 0 1 0 0 0 1 0 0 0 1\n20 0.1 0 0 1 0 0 0 1 0 0 0 1\n"
                                     "30 0.2 0 0 1 0 0 0 1 0 0 0 1\n");
    assert_int_equal(log3_read_dir(&d, &m, g_dir, err, sizeof(err)), -1);
    if (strstr(err, "log.txt: cut short of its truth: it ends after its 2 steps") == NULL ||
        strstr(err, "truth.txt goes on from line 3") == NULL)
        fail_msg("refused with: %s", err);
    tmpdir_write(g_dir, "truth.txt", "10 0 0 0 1 0 0 0 1 0 0 0 1\n20 0.1 0 0 1 0 0 0 1 0 0 0 1\n");
    assert_int_equal(log3_read_dir(&d, &m, g_dir, err, sizeof(err)), 0);
    assert_int_equal(d.n, 2);
    assert_int_equal(d.count[0], 1);
    assert_int_equal(d.sph[0].id, 3);
    drive3_free(&d);
    unlink(p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(simulated_drive_round_trips),
        cmocka_unit_test(point_log_round_trips),
        cmocka_unit_test(events_file_is_the_drive),
        cmocka_unit_test(malformed_lines_name_file_and_line),
    };
    return cmocka_run_group_tests(tests, tmpdir_setup, tmpdir_teardown);
}
