/* The log reader: a simulated log written and read back is the same; every kind of malformed
 * line gives an error that names the file and the line; nothing half-read is returned. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "conf.h"
#include "log.h"
#include "sim.h"

#include "tmpdir.h"

/* an input a reader must refuse, and a part of its error */
typedef struct {
    const char *text;
    const char *needle;
} bad_case_t;

static void round_trip(void **state)
{
    (void)state;
    sim_config_t c;
    char err[512];
    assert_int_equal(sim_scenario("planar-paper", NULL, NULL, &c, err, sizeof(err)), 0);
    c.laps = 1;
    drive_log_t a, b;
    assert_int_equal(sim_run(&c, 3, &a), 0);
    a.meta.seed = UINT64_MAX; /* any seed the tools take is written and read back */
    assert_int_equal(log_write_dir(&a, g_dir), 0);
    assert_int_equal(log_read_dir(&b, g_dir, err, sizeof(err)), 0);
    assert_true(b.meta.seed == UINT64_MAX);
    assert_int_equal(a.n_ev, b.n_ev);
    assert_int_equal(a.n_obs, b.n_obs);
    assert_int_equal(a.n_lm, b.n_lm);
    for (size_t i = 0; i < a.n_ev; i++) {
        assert_int_equal(a.ev[i].t_us, b.ev[i].t_us);
        assert_int_equal(a.ev[i].kind, b.ev[i].kind);
        assert_true(a.ev[i].v_mps == b.ev[i].v_mps && a.ev[i].u1 == b.ev[i].u1);
        assert_int_equal(a.ev[i].has_truth, b.ev[i].has_truth);
        assert_true(fabs(a.ev[i].tx - b.ev[i].tx) < 1e-12);
    }
    for (size_t i = 0; i < a.n_obs; i++) {
        assert_true(a.obs[i].range_m == b.obs[i].range_m && a.obs[i].bearing_rad == b.obs[i].bearing_rad);
        assert_int_equal(a.obs[i].id, b.obs[i].id);
    }
    assert_true(b.meta.vehicle.L_m == a.meta.vehicle.L_m && b.meta.sigma_v == a.meta.sigma_v);
    assert_string_equal(b.meta.scenario, "planar-paper");
    /* the simulator recommends retirement (nothing hides its landmarks), and a log says so */
    assert_int_equal(a.meta.retire_misses, 5);
    assert_int_equal(b.meta.retire_misses, 5);
    log_free(&b);
    const unsigned retire[3] = {0, 1, 255}; /* none: no line, read back as none; 1 and 255 as they are */
    for (int i = 0; i < 3; i++) {
        a.meta.retire_misses = retire[i];
        assert_int_equal(log_write_dir(&a, g_dir), 0);
        assert_int_equal(log_read_dir(&b, g_dir, err, sizeof(err)), 0);
        assert_int_equal(b.meta.retire_misses, retire[i]);
        log_free(&b);
    }
    /* the band's new landmarks: none by default (no line), else both figures as they were */
    assert_int_equal(a.meta.band_new_scans, 0);
    const unsigned band[3] = {0, 1, 255};
    const double sep[3] = {0.5, 0.0, 0.123456789};
    for (int i = 0; i < 3; i++) {
        a.meta.band_new_scans = band[i];
        a.meta.band_new_sep_m = sep[i];
        assert_int_equal(log_write_dir(&a, g_dir), 0);
        assert_int_equal(log_read_dir(&b, g_dir, err, sizeof(err)), 0);
        assert_int_equal(b.meta.band_new_scans, band[i]);
        if (band[i] != 0) {
            assert_true(b.meta.band_new_sep_m == sep[i]);
        }
        log_free(&b);
    }
    a.meta.band_new_scans = 0;
    assert_int_equal(log_read_dir(&b, g_dir, err, sizeof(err)), 0);
    log_free(&a);
    log_free(&b);
    sim_config_free(&c);
}

static void expect_error(const char *body, const char *needle)
{
    char path[300];
    snprintf(path, sizeof(path), "%s/bad.txt", g_dir);
    tmpdir_write(g_dir, "bad.txt", body);
    drive_log_t g;
    char err[512] = "";
    assert_int_not_equal(log_read_dir(&g, path, err, sizeof(err)), 0);
    if (strstr(err, needle) == NULL) {
        print_error("error '%s' does not contain '%s'\n", err, needle);
        fail();
    }
    assert_null(g.ev); /* nothing half-read is handed out */
}

/* a good log.txt beside a truth.txt or landmarks.txt of `body`: refused with `needle` */
static void expect_side_error(const char *name, const char *body, const char *needle)
{
    char path[300];
    snprintf(path, sizeof(path), "%s/%s", g_dir, name);
    tmpdir_write(g_dir, name, body);
    expect_error("# lslam-log 2\nC 0 1 0\nO 10 0\nC 20 1 0\n", needle);
    assert_int_equal(remove(path), 0);
}

static void malformed_lines_name_file_and_line(void **state)
{
    (void)state;
    const char *H = "# lslam-log 1\n";
    char buf[512];
    expect_error("C 0 1 0\n", "bad.txt:1: not an lslam log");
    expect_error("# lslam-log 3\n", "bad.txt:1: unsupported log version");
    snprintf(buf, sizeof(buf), "%sC 0 1 0\nC x 1 0\n", H);
    expect_error(buf, "bad.txt:3: expected a time stamp");
    snprintf(buf, sizeof(buf), "%sC 10 1 0\nC 5 1 0\n", H);
    expect_error(buf, "bad.txt:3: time goes backwards");
    snprintf(buf, sizeof(buf), "%sC 0 nan 0\n", H);
    expect_error(buf, "bad.txt:2: a control line");
    snprintf(buf, sizeof(buf), "%sC 0 1\n", H);
    expect_error(buf, "bad.txt:2: a control line");
    snprintf(buf, sizeof(buf), "%sC 0 1 1e39\n", H); /* finite in double, not as the core's float */
    expect_error(buf, "bad.txt:2: a control line");
    snprintf(buf, sizeof(buf), "%sO 0 1 1e39 0.1 -\n", H);
    expect_error(buf, "bad.txt:2: observation: expected finite range");
    snprintf(buf, sizeof(buf), "%sC 0 1 0 7\n", H);
    expect_error(buf, "bad.txt:2: a control line");
    snprintf(buf, sizeof(buf), "%sO 0 2 10 0.1 -\n", H);
    expect_error(buf, "bad.txt:2: observation: expected finite range");
    snprintf(buf, sizeof(buf), "%sO 0 1 10 0.1 - 4 0.2 -\n", H);
    expect_error(buf, "bad.txt:2: observation line: more values");
    snprintf(buf, sizeof(buf), "%sO 0 1 -3 0.1 -\n", H);
    expect_error(buf, "bad.txt:2: observation: range must be > 0");
    snprintf(buf, sizeof(buf), "%sO 0 1 0 0.1 -\n", H);
    expect_error(buf, "bad.txt:2: observation: range must be > 0");
    snprintf(buf, sizeof(buf), "%sO 0 1 3 0.1 x\n", H);
    expect_error(buf, "bad.txt:2: observation: expected a landmark id");
    snprintf(buf, sizeof(buf), "%sO 0 9999 3 0.1 -\n", H);
    expect_error(buf, "bad.txt:2: an observation line");
    snprintf(buf, sizeof(buf), "%sX 0\n", H);
    expect_error(buf, "bad.txt:2: unknown line type");
    snprintf(buf, sizeof(buf), "%s# car 2.8 x\n", H);
    expect_error(buf, "bad.txt:2: car needs L H a b");
    expect_error("", "empty or not an lslam log");
    /* the header: every number finite, nothing after the last, each in its range */
    const bad_case_t hdr[] = {
        {"# noise nan 0.01 0.1 0.01\n", "bad.txt:2: noise needs"},
        {"# noise 0.7 0.01 0.1\n", "bad.txt:2: noise needs"},
        {"# noise 0.7 -0.01 0.1 0.01\n", "bad.txt:2: noise needs"},
        {"# sensor 30 2.09x\n", "bad.txt:2: sensor needs"},
        {"# sensor 0 2.09\n", "bad.txt:2: sensor needs"},
        {"# sensor 30 0\n", "bad.txt:2: sensor needs"},
        {"# association 0 11.8\n", "bad.txt:2: association needs"},
        {"# association inf 11.8\n", "bad.txt:2: association needs"},
        {"# association 11.8 0\n", "bad.txt:2: association needs"},
        {"# retire 0\n", "bad.txt:2: retire needs"},
        {"# retire 256\n", "bad.txt:2: retire needs"},
        {"# retire 2.5\n", "bad.txt:2: retire needs"},
        {"# retire 5 6\n", "bad.txt:2: retire needs"},
        {"# retire nan\n", "bad.txt:2: retire needs"},
        {"# band 0 0.5\n", "bad.txt:2: band needs"},
        {"# band 256 0.5\n", "bad.txt:2: band needs"},
        {"# band 5\n", "bad.txt:2: band needs"},
        {"# band 5 -0.1\n", "bad.txt:2: band needs"},
        {"# band 5 nan\n", "bad.txt:2: band needs"},
        {"# band 5 0.5 1\n", "bad.txt:2: band needs"},
        {"# start 0 0 0 junk\n", "bad.txt:2: start needs"},
        {"# start 0 1e39 0\n", "bad.txt:2: start needs"},
        {"# seed -3\n", "bad.txt:2: seed needs"},
        {"# seed 3 4\n", "bad.txt:2: seed needs"},
        {"# seed 18446744073709551616\n", "bad.txt:2: seed needs"}, /* 2^64 */
        {"# scenario a b\n", "bad.txt:2: scenario needs"},
        {"# car 2.8 0.7 3.7 0.5 9\n", "bad.txt:2: car needs"},
    };
    for (size_t i = 0; i < sizeof(hdr) / sizeof(hdr[0]); i++) {
        snprintf(buf, sizeof(buf), "%s%s", H, hdr[i].text);
        expect_error(buf, hdr[i].needle);
    }
    /* truth.txt and landmarks.txt, as strictly */
    expect_side_error("truth.txt", "# t x y phi\n0 0 0 0\n10 nan 0 0\n", "truth.txt:3: expected 't_us x y phi'");
    expect_side_error("truth.txt", "0 0 0 0 junk\n", "truth.txt:1: expected 't_us x y phi'");
    expect_side_error("truth.txt", "10 0 0 0\n0 0 0 0\n", "truth.txt:2: time goes backwards");
    expect_side_error("landmarks.txt", "1 2 3\n2 nan 3\n", "landmarks.txt:2: expected 'id x y'");
    expect_side_error("landmarks.txt", "-1 2 3\n", "landmarks.txt:1: expected 'id x y'");
    expect_side_error("landmarks.txt", "1 2 3 4\n", "landmarks.txt:1: expected 'id x y'");
    expect_side_error("landmarks.txt", "4294967295 2 3\n", "landmarks.txt:1: expected 'id x y'"); /* the unknown id */
    /* comments, blank lines and CRLF endings in both are fine, and read */
    tmpdir_write(g_dir, "truth.txt", "# t x y phi\r\n\n0 1 2 0.5\r\n  \n20 3 4 0.25\n");
    tmpdir_write(g_dir, "landmarks.txt", "# id x y\n\n7 5 6\r\n\t\n8 -1 -2\n");
    tmpdir_write(g_dir, "bad.txt", "# lslam-log 2\nC 0 1 0\nO 10 0\nC 20 1 0\n");
    drive_log_t ok;
    char path[300];
    char why[512] = "";
    snprintf(path, sizeof(path), "%s/bad.txt", g_dir);
    if (log_read_dir(&ok, path, why, sizeof(why)) != 0) fail_msg("refused: %s", why);
    assert_true(ok.n_ev == 3 && ok.ev[0].has_truth && !ok.ev[1].has_truth && ok.ev[2].has_truth);
    assert_true(ok.ev[0].tx == 1.0 && ok.ev[2].tphi == 0.25);
    assert_true(ok.n_lm == 2 && ok.lm[0].id == 7 && ok.lm[1].y == -2.0);
    log_free(&ok);
    /* a log cut short of its truth (the truth goes on past its last record): refused, and the
     * log named, not the truth */
    tmpdir_write(g_dir, "truth.txt", "0 1 2 0.5\n20 3 4 0.25\n30 3 4 0.25\n");
    drive_log_t cut;
    assert_int_not_equal(log_read_dir(&cut, path, why, sizeof(why)), 0);
    if (strstr(why, "bad.txt: cut short of its truth: its last record is at 20 us, truth.txt goes on from line 3") == NULL)
        fail_msg("refused with: %s", why);
    assert_null(cut.ev);
    assert_int_equal(remove(path), 0);
    snprintf(path, sizeof(path), "%s/truth.txt", g_dir);
    assert_int_equal(remove(path), 0);
    snprintf(path, sizeof(path), "%s/landmarks.txt", g_dir);
    assert_int_equal(remove(path), 0);
    drive_log_t g;
    char err[512];
    assert_int_not_equal(log_read_dir(&g, "/nonexistent/dir/log.txt", err, sizeof(err)), 0);
    assert_non_null(strstr(err, "No such file"));
}

/* version 2: the rate model's vehicle ("# robot a b") and its odometry records (R t v omega), in
 * a written and read simulated drive of planar-diffdrive; version 1 logs (cars) still read; the
 * two kinds of vehicle and record never mix */
static void version_2_rate_odometry(void **state)
{
    (void)state;
    sim_config_t c;
    char err[512];
    assert_int_equal(sim_scenario("planar-diffdrive", NULL, NULL, &c, err, sizeof(err)), 0);
    c.laps = 1;
    drive_log_t a, b;
    assert_int_equal(sim_run(&c, 3, &a), 0);
    assert_int_equal(log_write_dir(&a, g_dir), 0);
    char path[300];
    snprintf(path, sizeof(path), "%s/log.txt", g_dir);
    FILE *fp = fopen(path, "r");
    assert_non_null(fp);
    char line[256];
    assert_non_null(fgets(line, sizeof(line), fp));
    assert_string_equal(line, "# lslam-log 2\n");
    size_t nr = 0, nc = 0, turns = 0, reverse = 0;
    while (fgets(line, sizeof(line), fp) != NULL) {
        nr += line[0] == 'R';
        nc += line[0] == 'C';
    }
    fclose(fp);
    assert_int_equal(log_read_dir(&b, g_dir, err, sizeof(err)), 0);
    assert_int_equal(b.meta.vehicle.motion, LSLAM_MOTION_RATE);
    assert_true(b.meta.vehicle.a_m == a.meta.vehicle.a_m && b.meta.vehicle.b_m == a.meta.vehicle.b_m);
    assert_int_equal(a.n_ev, b.n_ev);
    for (size_t i = 0; i < a.n_ev; i++) {
        assert_int_equal(a.ev[i].kind, b.ev[i].kind);
        assert_true(a.ev[i].v_mps == b.ev[i].v_mps && a.ev[i].u1 == b.ev[i].u1);
        if (b.ev[i].kind == 'C' && fabs(b.ev[i].v_mps) < 0.6 && fabs(b.ev[i].u1) > 0.5) turns++;
        if (b.ev[i].kind == 'C' && b.ev[i].v_mps < -0.6) reverse++;
    }
    assert_true(nr > 1000 && nc == 0);
    assert_true(turns > 50 && reverse > 100); /* the drive turns on the spot and reverses */
    log_free(&a);
    log_free(&b);
    sim_config_free(&c);
    /* a version 1 log is a car's */
    expect_error("# lslam-log 1\nR 0 1 0\n", "bad.txt:2: a rate odometry line (R) needs '# lslam-log 2'");
    expect_error("# lslam-log 1\n# robot 0.1 0\n", "bad.txt:2: '# robot' (the rate model) needs '# lslam-log 2'");
    expect_error("# lslam-log 2\nR 0 1 0\n", "bad.txt:2: a rate odometry line (R) needs the '# robot a b' header");
    expect_error("# lslam-log 2\n# robot 0.1 0\nC 0 1 0\n", "bad.txt:3: a car odometry line (C) in a log of a '# robot'");
    expect_error("# lslam-log 2\n# robot 0.1 0\n# car 2 0 0 0\n", "bad.txt:3: a log has one vehicle");
    expect_error("# lslam-log 2\n# car 2 0 0 0\n# robot 0.1 0\n", "bad.txt:3: a log has one vehicle");
    expect_error("# lslam-log 2\nC 0 1 0\n# robot 0.1 0\n", "bad.txt:3: '# robot' after car odometry");
    expect_error("# lslam-log 2\n# robot 0.1\n", "bad.txt:2: robot needs a b");
    expect_error("# lslam-log 2\n# robot 0.1 0 7\n", "bad.txt:2: robot needs a b");
    expect_error("# lslam-log 2\n# car 2 0 0 0 9\n", "bad.txt:2: car needs L H a b");
    expect_error("# lslam-log 2\n# robot 0.1 0\nR 0 1 0\n# robot 5 5\n", "bad.txt:4: a log has one vehicle line");
    expect_error("# lslam-log 2x\n", "bad.txt:1: unsupported log version");
    /* no drive in it: refused, not a run of nothing */
    expect_error("# lslam-log 1\n", "bad.txt: a header and no record: no drive to run");
    expect_error("# lslam-log 1\nC 0 1 0\nC 5 1 0\n", "bad.txt: no scan (O record): no drive to run");
    expect_error("# lslam-log 1\nO 5 1 3 0.2 -\n", "bad.txt: no odometry (C record): no drive to run");
    expect_error("# lslam-log 4294967297\n", "bad.txt:1: unsupported log version");
    expect_error("# lslam-log 2\n# robot 0.1 0\nR 0 1 nan\n", "bad.txt:3: a rate odometry line is 'R t_us v_mps omega_rps'");
    /* version 1 and a version 2 car log read alike (the drive's truth.txt is not theirs) */
    char truth[300];
    snprintf(truth, sizeof(truth), "%s/truth.txt", g_dir);
    assert_int_equal(remove(truth), 0);
    for (int v = 1; v <= 2; v++) {
        fp = fopen(path, "w");
        fprintf(fp, "# lslam-log %d\n# car 2.5 0.1 0.2 0.3\nC 0 1 0.1\nO 5 1 3 0.2 -\n", v);
        fclose(fp);
        assert_int_equal(log_read_dir(&b, path, err, sizeof(err)), 0);
        assert_int_equal(b.meta.vehicle.motion, LSLAM_MOTION_CAR);
        assert_true(b.meta.vehicle.L_m == 2.5f && b.n_ev == 2 && b.ev[0].u1 == 0.1f);
        log_free(&b);
    }
}

static void octave_map_reader(void **state)
{
    (void)state;
    char path[300];
    snprintf(path, sizeof(path), "%s/map.txt", g_dir);
    tmpdir_write(g_dir, "map.txt", "#type rows columns\nlm 2 2\n1 2\n3 4\n\nwp 2 2\n0 0\n10 0\n");
    sim_config_t c;
    memset(&c, 0, sizeof(c));
    char err[512];
    assert_int_equal(sim_read_octave_map(path, &c, err, sizeof(err)), 0);
    assert_int_equal(c.n_lm, 2);
    assert_int_equal(c.n_wp, 2);
    assert_true(c.lm[1][1] == 4.0);
    sim_config_free(&c);
    tmpdir_write(g_dir, "map.txt", "lm 3 2\n1 2\n3 4\n");
    assert_int_not_equal(sim_read_octave_map(path, &c, err, sizeof(err)), 0);
    assert_non_null(strstr(err, "map.txt:4: expected row 3 of 3"));
    /* a row of three numbers, NaN, a header with more than its three words, an unknown block */
    const bad_case_t bad[] = {
        {"lm 2 2\n1 2 3\n3 4\n", "map.txt:2: expected row 1 of 2"},
        {"lm 2 2\n1 2\nnan 4\n", "map.txt:3: expected row 2 of 2"},
        {"lm 2 2 x\n1 2\n3 4\n", "map.txt:1: expected a block header"},
        {"lm 1 2\n1 2\nxy 1 2\n0 0\n", "map.txt:3: unknown block 'xy'"},
    };
    for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
        tmpdir_write(g_dir, "map.txt", bad[i].text);
        assert_int_not_equal(sim_read_octave_map(path, &c, err, sizeof(err)), 0);
        if (strstr(err, bad[i].needle) == NULL) fail_msg("'%s': '%s', expected '%s'", bad[i].text, err, bad[i].needle);
    }
    /* the public Bailey map, read in place */
    char bailey[512];
    snprintf(bailey, sizeof(bailey), "%s/sim_maps/bailey_example_webmap.txt", conf_data_root());
    if (access(bailey, R_OK) != 0) {
        printf("skip: %s is absent\n", bailey);
        return;
    }
    assert_int_equal(sim_read_octave_map(bailey, &c, err, sizeof(err)), 0);
    assert_int_equal(c.n_lm, 35);
    assert_int_equal(c.n_wp, 17);
    sim_config_free(&c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(round_trip),
        cmocka_unit_test(malformed_lines_name_file_and_line),
        cmocka_unit_test(version_2_rate_odometry),
        cmocka_unit_test(octave_map_reader),
    };
    return cmocka_run_group_tests_name("log", tests, tmpdir_setup, tmpdir_teardown);
}
