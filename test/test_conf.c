/* The configuration files of data/: the shipped ones load with their documented values; a bad
 * file is refused with FILE:LINE and what is wrong (syntax, unknown key, repeated key, value out
 * of range, not a number, missing key, unknown vehicle). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <math.h>

#include <cmocka.h>
#include <sys/stat.h>

#include "cli.h"
#include "common.h"
#include "conf.h"
#include "run.h"
#include "params3.h"
#include "helpers.h"
#include "tmpdir.h"

static void shipped_files_load(void **state)
{
    (void)state;
    unsetenv("LSLAM_CONFIG_DIR");
    log_meta_t m;
    memset(&m, 0, sizeof(m));
    double fit = 0.0;
    char err[512] = "";
    assert_int_equal(conf_dataset("victoria-park", &m, &fit, err, sizeof(err)), 0);
    const lslam_vehicle_t acfr = lslam_car_acfr();
    assert_memory_equal(&m.vehicle, &acfr, sizeof(acfr)); /* the vehicle file is the core's ACFR car */
    assert_float_equal(m.sigma_v, 0.5, 0);
    assert_float_equal(m.sigma_steer, 5.0 * M_PI / 180.0, 1e-15);
    assert_float_equal(m.max_range, 40.0, 0);
    assert_float_equal(m.fov, M_PI, 1e-12);
    assert_int_equal(m.promote_hits, 3);
    assert_int_equal(m.delete_misses, 5);
    assert_int_equal(m.has_promote_scans, 0); /* absent: the filter's default window */
    assert_float_equal(m.new_chi2, 30.0, 0);
    assert_float_equal(fit, 30.0, 0);
    assert_int_equal(m.detector, DETECTOR_TREES);
    memset(&m, 0, sizeof(m));
    assert_int_equal(conf_dataset("car-park", &m, &fit, err, sizeof(err)), 0);
    assert_float_equal(m.sigma_range, 0.1, 0);
    assert_int_equal(m.promote_hits, 0); /* absent: the filter's default */
    assert_float_equal(fit, 10.0, 0);
    assert_int_equal(m.detector, DETECTOR_REFLECTORS);
    /* the live process's file: its bound on the updates per step */
    live_conf_t lc;
    char path[512];
    snprintf(path, sizeof(path), "%s/live.conf", conf_dir());
    assert_int_equal(conf_live(path, &lc, err, sizeof(err)), 0);
    assert_int_equal(lc.max_updates, 10);
    assert_int_equal(lc.particles, 20);
}

/* a dataset file `text` next to a good vehicle file: expect the error to contain `needle` */
static void expect_error(const char *text, const char *needle)
{
    tmpdir_write(g_dir, "t.conf", text);
    log_meta_t m;
    double fit;
    char err[512] = "";
    assert_int_not_equal(conf_dataset("t", &m, &fit, err, sizeof(err)), 0);
    if (strstr(err, needle) == NULL) fail_msg("expected '%s' in: %s", needle, err);
}

#define GOOD                                                                                       \
    "vehicle = v\ndetector = trees\nsigma_speed_mps = 0.5\nsigma_steer_deg = 5\nsigma_range_m = 0.5\n"              \
    "sigma_bearing_deg = 3\nmax_range_m = 40\nfov_deg = 180\ngate_chi2 = 9.21\nnew_chi2 = 30\n"    \
    "start_fit_m = 30\n"

static void bad_files_name_file_and_line(void **state)
{
    (void)state;
    char vdir[512];
    snprintf(vdir, sizeof(vdir), "%s/vehicles", g_dir);
    mkdir(vdir, 0755);
    setenv("LSLAM_CONFIG_DIR", g_dir, 1);
    tmpdir_write(g_dir, "vehicles/v.conf", "wheelbase_m = 2.83\nencoder_offset_m = 0.76\nlaser_ahead_m = 3.78\nlaser_left_m = 0.5\n");
    log_meta_t m;
    double fit;
    char err[512];
    tmpdir_write(g_dir, "t.conf", GOOD "# a comment\n\n   # indented comment\n");
    assert_int_equal(conf_dataset("t", &m, &fit, err, sizeof(err)), 0);
    expect_error(GOOD "colour = red\n", "t.conf:12: unknown key 'colour'");
    expect_error(GOOD "promot_hits = 3\n", "t.conf:12: unknown key 'promot_hits': did you mean 'promote_hits'?");
    /* the suggestion: two edits at most (insertions, deletions, substitutions), never a farther key */
    expect_error(GOOD "promote_hitz = 3\n", "unknown key 'promote_hitz': did you mean 'promote_hits'?");
    expect_error(GOOD "prmote_hts = 3\n", "unknown key 'prmote_hts': did you mean 'promote_hits'?");
    expect_error(GOOD "xpromote_hitsx = 3\n", "unknown key 'xpromote_hitsx': did you mean 'promote_hits'?");
    {
        tmpdir_write(g_dir, "t.conf", GOOD "prmte_hts = 3\n");
        log_meta_t m3;
        double fit3;
        char e3[512] = "";
        assert_int_not_equal(conf_dataset("t", &m3, &fit3, e3, sizeof(e3)), 0);
        if (strstr(e3, "t.conf:12: unknown key 'prmte_hts'") == NULL || strstr(e3, "did you mean") != NULL)
            fail_msg("three edits away: %s", e3);
        tmpdir_write(g_dir, "t.conf", GOOD "delete_missesxyz = 3\n");
        assert_int_not_equal(conf_dataset("t", &m3, &fit3, e3, sizeof(e3)), 0);
        if (strstr(e3, "did you mean") != NULL) fail_msg("three insertions away: %s", e3);
        /* three substitutions at the start: every character counts */
        tmpdir_write(g_dir, "t.conf", GOOD "xyzmote_hits = 3\n");
        assert_int_not_equal(conf_dataset("t", &m3, &fit3, e3, sizeof(e3)), 0);
        if (strstr(e3, "did you mean") != NULL) fail_msg("three substitutions away: %s", e3);
    }
    expect_error(GOOD "max_range_m = 30\n", "t.conf:12: 'max_range_m' again (first set on line 7)");
    expect_error(GOOD "just words\n", "t.conf:12: expected 'key = value'");
    expect_error(GOOD "promote_hits = 0\n", "t.conf:12: promote_hits = 0: must be a whole number in [1, 255]");
    expect_error(GOOD "promote_scans = 256\n", "t.conf:12: promote_scans = 256: must be a whole number in [0, 255]");
    expect_error(GOOD "retire_misses = 256\n", "t.conf:12: retire_misses = 256: must be a whole number in [0, 255]");
    expect_error(GOOD "retire_misses = 2.5\n", "t.conf:12: retire_misses = 2.5: must be a whole number in [0, 255]");
    expect_error(GOOD "retire_misses = five\n", "t.conf:12: retire_misses = five");
    expect_error(GOOD "promote_hits = -3\n", "t.conf:12: promote_hits = -3");
    expect_error(GOOD "band_new_scans = 256\n", "t.conf:12: band_new_scans = 256: must be a whole number in [0, 255]");
    expect_error(GOOD "band_new_scans = 5\nband_new_sep_m = -0.5\n", "t.conf:13: band_new_sep_m = -0.5: must be in [0, 1000]");
    expect_error(GOOD "band_new_scans = 5\nband_new_sep_m = nan\n", "t.conf:13: band_new_sep_m = nan: not a number");
    expect_error(GOOD "band_new_sep_m = 0.5\n", "t.conf:12: band_new_sep_m is for the band's new landmarks: give band_new_scans too");
    expect_error(GOOD "band_new_scans = 0\nband_new_sep_m = 0.5\n",
                 "t.conf:13: band_new_sep_m with band_new_scans = 0 (line 12): the band's new landmarks are off");
    /* the band's new landmarks: read with their separation, 0.5 m when not given, off when absent */
    tmpdir_write(g_dir, "t.conf", GOOD "band_new_scans = 5\nband_new_sep_m = 0.75\n");
    assert_int_equal(conf_dataset("t", &m, &fit, err, sizeof(err)), 0);
    assert_true(m.band_new_scans == 5 && m.band_new_sep_m == 0.75);
    tmpdir_write(g_dir, "t.conf", GOOD "band_new_scans = 2\n");
    assert_int_equal(conf_dataset("t", &m, &fit, err, sizeof(err)), 0);
    assert_true(m.band_new_scans == 2 && m.band_new_sep_m == 0.5);
    tmpdir_write(g_dir, "t.conf", GOOD);
    assert_int_equal(conf_dataset("t", &m, &fit, err, sizeof(err)), 0);
    assert_int_equal(m.band_new_scans, 0);
    expect_error("vehicle = v\ndetector = trees\nsigma_speed_mps = fast\n", "t.conf:3: sigma_speed_mps = fast: not a number");
    expect_error("vehicle = v\ndetector = trees\nsigma_speed_mps = nan\n", "t.conf:3: sigma_speed_mps = nan: not a number");
    expect_error("vehicle = v\ndetector = trees\nsigma_speed_mps = 0.5x\n", "t.conf:3: sigma_speed_mps = 0.5x: not a number");
    expect_error("vehicle = v\ndetector = trees\nsigma_speed_mps = 50\n", "t.conf:3: sigma_speed_mps = 50: must be in [0.0001, 10]");
    expect_error("vehicle = v\ndetector = trees\nsigma_speed_mps = 0.5\n", "'sigma_steer_deg' is missing");
    expect_error("sigma_speed_mps = 0.5\n", "'vehicle' is missing");
    expect_error("vehicle = v\nsigma_speed_mps = 0.5\n", "'detector' is missing");
    expect_error("vehicle = v\ndetector = rocks\n", "t.conf:2: detector = rocks: must be trees or reflectors");
    expect_error("vehicle = ../../etc/passwd\ndetector = trees\n", "letters, digits");
    expect_error("vehicle = w\ndetector = trees\n", "vehicles/w.conf");
    /* new_chi2 below the gate: the range names the gate */
    tmpdir_write(g_dir, "t.conf", "vehicle = v\ndetector = trees\nsigma_speed_mps = 0.5\nsigma_steer_deg = 5\nsigma_range_m = 0.5\n"
                         "sigma_bearing_deg = 3\nmax_range_m = 40\nfov_deg = 180\ngate_chi2 = 9.21\nnew_chi2 = 5\n"
                         "start_fit_m = 30\n");
    assert_int_not_equal(conf_dataset("t", &m, &fit, err, sizeof(err)), 0);
    assert_non_null(strstr(err, "t.conf:10: new_chi2 = 5: must be in [9.21,"));
    /* the vehicle file's own errors name it */
    tmpdir_write(g_dir, "vehicles/v.conf", "wheelbase_m = 0.01\nencoder_offset_m = 0.76\nlaser_ahead_m = 3.78\nlaser_left_m = 0.5\n");
    expect_error(GOOD, "vehicles/v.conf:1: wheelbase_m = 0.01: must be in [0.1, 100]");
    tmpdir_write(g_dir, "vehicles/v.conf", "wheelbase_m = 2\n");
    expect_error(GOOD, "vehicles/v.conf: 'encoder_offset_m' is missing");
    /* a line too long for the reader */
    char longline[700];
    memset(longline, 'x', sizeof(longline) - 2);
    longline[sizeof(longline) - 2] = '\n';
    longline[sizeof(longline) - 1] = '\0';
    expect_error(longline, "t.conf:1: line longer than");
    /* a required key misspelt: the slip is named at its line, with the key meant */
    tmpdir_write(g_dir, "vehicles/v.conf", "wheelbase_m = 2.83\nencoder_offset_m = 0.76\nlaser_ahead_m = 3.78\nlaser_left_m = 0.5\n");
    expect_error("vehicle = v\ndetector = trees\nsigma_speed_mps = 0.5\nsigma_steer_deg = 5\nsigma_rnge_m = 0.5\n",
                 "t.conf:5: unknown key 'sigma_rnge_m': did you mean 'sigma_range_m'? (sigma_range_m is required)");
    expect_error("vehicel = v\ndetector = trees\n", "t.conf:1: unknown key 'vehicel': did you mean 'vehicle'?");
    /* the vehicle inline (what a drive's recorded settings hold), or by name, not both */
    tmpdir_write(g_dir, "t.conf", "wheelbase_m = 2.5\nencoder_offset_m = 0.5\nlaser_ahead_m = 3\nlaser_left_m = 0.25\n"
                                  "detector = trees\nsigma_speed_mps = 0.5\nsigma_steer_deg = 5\nsigma_range_m = 0.5\n"
                                  "sigma_bearing_deg = 3\nmax_range_m = 40\nfov_deg = 180\ngate_chi2 = 9.21\nnew_chi2 = 30\n"
                                  "start_fit_m = 30\n");
    assert_int_equal(conf_dataset("t", &m, &fit, err, sizeof(err)), 0);
    assert_true(m.vehicle.L_m == 2.5f && m.vehicle.H_m == 0.5f && m.vehicle.a_m == 3.0f && m.vehicle.b_m == 0.25f);
    expect_error("vehicle = v\nwheelbase_m = 2.5\n", "t.conf:2: the vehicle is given twice: by name (line 1) and inline");
    expect_error("wheelbase_m = 2.5\ndetector = trees\n", "t.conf: 'encoder_offset_m' is missing");
    unsetenv("LSLAM_CONFIG_DIR");
}

/* the shipped live file's text into text (cap bytes) */
static void read_live_conf(char *text, size_t cap)
{
    char src[512];
    snprintf(src, sizeof(src), "%s/live.conf", conf_dir());
    FILE *fp = fopen(src, "r");
    assert_non_null(fp);
    const size_t k = fread(text, 1, cap - 1, fp);
    fclose(fp);
    text[k] = '\0';
}

/* the live file: particles beyond the build's capacity named at its line; a seed that is no whole
 * number refused */
static void live_file_limits(void **state)
{
    (void)state;
    unsetenv("LSLAM_CONFIG_DIR");
    char text[8192];
    read_live_conf(text, sizeof(text));
    char *p = strstr(text, "particles = 20");
    assert_non_null(p);
    char bad[8300];
    snprintf(bad, sizeof(bad), "%.*sparticles = %d%s", (int)(p - text), text, LSLAM_MAX_PARTICLES + 1,
             p + strlen("particles = 20"));
    live_conf_t lc;
    char err[512] = "";
    assert_int_not_equal(conf_live_text("mine.conf", bad, &lc, err, sizeof(err)), 0);
    char want[200];
    snprintf(want, sizeof(want), "particles = %d: must be a whole number in [1, %d]", LSLAM_MAX_PARTICLES + 1,
             LSLAM_MAX_PARTICLES);
    if (strstr(err, want) == NULL || strncmp(err, "mine.conf:", 10) != 0) fail_msg("refused with: %s", err);
    /* a GPIO line, even line 0, with no chip to hold it */
    p = strstr(text, "gpio_step_line = -1");
    assert_non_null(p);
    snprintf(bad, sizeof(bad), "%.*sgpio_step_line = 0%s", (int)(p - text), text, p + strlen("gpio_step_line = -1"));
    assert_int_not_equal(conf_live_text("mine.conf", bad, &lc, err, sizeof(err)), 0);
    if (strstr(err, "a GPIO line is given but no gpio_chip") == NULL) fail_msg("refused with: %s", err);
    p = strstr(text, "seed = 1\n");
    assert_non_null(p);
    snprintf(bad, sizeof(bad), "%.*sseed = 1.5\n%s", (int)(p - text), text, p + strlen("seed = 1\n"));
    assert_int_not_equal(conf_live_text("mine.conf", bad, &lc, err, sizeof(err)), 0);
    if (strstr(err, "seed = 1.5: a whole number") == NULL) fail_msg("refused with: %s", err);
}

/* the joint compatibility search from a live file, planar and 6-DoF (the filters' parameter,
 * and the drive record's line a replay reads back): 0, 1 or 2, anything else refused at its line */
static void live_joint_compat(void **state)
{
    (void)state;
    unsetenv("LSLAM_CONFIG_DIR");
    char text[8192], mine[8300];
    read_live_conf(text, sizeof(text));
    live_conf_t lc;
    char err[512] = "";
    if (conf_live_text("j.conf", text, &lc, err, sizeof(err)) != 0) fail_msg("refused: %s", err);
    assert_int_equal(lc.joint_compat, 0); /* absent: off */
    snprintf(mine, sizeof(mine), "%sjoint_compat = 2\n", text);
    if (conf_live_text("j.conf", mine, &lc, err, sizeof(err)) != 0) fail_msg("refused: %s", err);
    assert_int_equal(lc.joint_compat, 2);
    static const char *const bad[] = {"3", "-1", "two", "1.5", ""};
    for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
        snprintf(mine, sizeof(mine), "%sjoint_compat = %s\n", text, bad[i]);
        assert_int_not_equal(conf_live_text("j.conf", mine, &lc, err, sizeof(err)), 0);
        if (strstr(err, "j.conf:") == NULL || strstr(err, "joint_compat") == NULL) fail_msg("refused with: %s", err);
    }
    if (conf_live_text("j.conf", "dof = 6\njoint_compat = 1\n", &lc, err, sizeof(err)) != 0) fail_msg("refused: %s", err);
    assert_int_equal(lc.prm3.joint_compat, 1);
}

/* dof = 6: the shipped 6-DoF file loads with its values (the 6-DoF parameters by their names, the
 * rest the filter's defaults, the start rotation from heading, pitch and roll); what does not
 * apply to a 6-DoF drive, an unknown or a bad setting is refused at its line */
static void live3_file(void **state)
{
    (void)state;
    unsetenv("LSLAM_CONFIG_DIR");
    live_conf_t lc;
    char path[512], err[512] = "";
    snprintf(path, sizeof(path), "%s/live3.conf", conf_dir());
    if (conf_live(path, &lc, err, sizeof(err)) != 0) fail_msg("refused: %s", err);
    assert_int_equal(lc.dof, 6);
    lslam3_params_t d;
    lslam3_params_default(&d);
    assert_int_equal(lc.prm3.motion, LSLAM3_MOTION_AIRPLANE);
    assert_float_equal(lc.prm3.sigma_range_m, 0.1f, 0);
    assert_float_equal(lc.prm3.sigma_w_rps[1], 0.0174532924f, 0);
    assert_float_equal(lc.prm3.max_obs_range_m, 8.0f, 0);
    assert_int_equal(lc.prm3.active_slots, 30);
    assert_int_equal(lc.prm3.n_particles, 20);
    assert_int_equal(lc.prm3.kind, LSLAM_FILTER_LSLAM);
    assert_float_equal(lc.prm3.ci_w_min, d.ci_w_min, 0); /* not given: the default */
    assert_string_equal(lc.controls3_channel, "CONTROLS3");
    assert_string_equal(lc.points3d_channel, "POINTS3D");
    const float I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    for (int i = 0; i < 9; i++) assert_float_equal(lc.start_R[i], I[i], 1e-7);
    /* heading 90, pitch 30, roll 0: body X along world (0, cos 30, -sin 30) */
    static const char base[] = "dof = 6\nstart_heading_deg = 90\nstart_pitch_deg = 30\nstart_z_m = 2\n";
    if (conf_live_text("m.conf", base, &lc, err, sizeof(err)) != 0) fail_msg("refused: %s", err);
    assert_float_equal(lc.start_R[0], 0.0, 1e-6);
    assert_float_equal(lc.start_R[3], cos(M_PI / 6), 1e-6);
    assert_float_equal(lc.start_R[6], -sin(M_PI / 6), 1e-6);
    assert_float_equal(lc.start_p[2], 2.0, 0);
    assert_float_equal(lc.prm3.max_obs_range_m, d.max_obs_range_m, 0);
    assert_int_equal(lc.prm3.retire_misses, 0); /* not given: off */
    /* the 6-DoF filter's retirement by its parameters' names (the planar file's key for one) */
    static const char ret[] = "dof = 6\nretire_misses = 7\nretire_chi2 = 20\n";
    if (conf_live_text("m.conf", ret, &lc, err, sizeof(err)) != 0) fail_msg("refused: %s", err);
    assert_int_equal(lc.prm3.retire_misses, 7);
    assert_float_equal(lc.prm3.retire_chi2, 20.0f, 0);
    /* heading, pitch and roll together: R = Rz(heading) Ry(pitch) Rx(roll), composed here */
    static const char hpr[] = "dof = 6\nstart_heading_deg = 40\nstart_pitch_deg = -25\nstart_roll_deg = 70\n";
    if (conf_live_text("m.conf", hpr, &lc, err, sizeof(err)) != 0) fail_msg("refused: %s", err);
    {
        const double y = 40 * M_PI / 180, pt = -25 * M_PI / 180, r = 70 * M_PI / 180;
        const double Rz[9] = {cos(y), -sin(y), 0, sin(y), cos(y), 0, 0, 0, 1};
        const double Ry[9] = {cos(pt), 0, sin(pt), 0, 1, 0, -sin(pt), 0, cos(pt)};
        const double Rx[9] = {1, 0, 0, 0, cos(r), -sin(r), 0, sin(r), cos(r)};
        double A[9], R[9];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                A[3 * i + j] = 0;
                for (int q = 0; q < 3; q++) A[3 * i + j] += Rz[3 * i + q] * Ry[3 * q + j];
            }
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                R[3 * i + j] = 0;
                for (int q = 0; q < 3; q++) R[3 * i + j] += A[3 * i + q] * Rx[3 * q + j];
            }
        for (int i = 0; i < 9; i++) assert_float_equal(lc.start_R[i], R[i], 1e-6);
    }
    static const struct {
        const char *line, *want;
    } bad[] = {
        {"can_interface = can0\n", "m.conf:5: can_interface = can0: a 6-DoF drive's controls come over LCM"},
        {"detector = trees\n", "m.conf:5: 'detector' is a planar drive's setting"},
        {"lidar_channel = L\n", "m.conf:5: 'lidar_channel' is a planar drive's setting"},
        {"features_channel = F\n", "m.conf:5: 'features_channel' is a planar drive's setting"},
        {"retire_misses = 256\n", "m.conf:5: retire_misses = 256: not a value of this setting"},
        {"active_slots = 65536\n", "m.conf:5: active_slots = 65536: not a value of this setting"},
        {"sigma_az_rad = fast\n", "m.conf:5: sigma_az_rad = fast: not a value of this setting"},
        {"active_slots = 70000\n", "m.conf:5: active_slots = 70000: not a value of this setting"},
        {"motion = boat\n", "m.conf:5: motion = boat"},
        {"n_particles = 5\n", "m.conf:5: 'n_particles': the file says it as 'particles'"},
        {"filter = lslam-paper\n", "filter = lslam-paper: the 6-DoF filters are"},
        {"sigma_az = 0.1\n", "sigma_az"},
        {"dof = 3\n", "dof = 3: 2 (a planar drive) or 6"},
    };
    for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
        char text[512];
        snprintf(text, sizeof(text), "%s%s", strcmp(bad[i].line, "dof = 3\n") == 0 ? "" : base, bad[i].line);
        err[0] = '\0';
        assert_int_not_equal(conf_live_text("m.conf", text, &lc, err, sizeof(err)), 0);
        if (strstr(err, bad[i].want) == NULL) fail_msg("'%s': expected '%s' in: %s", bad[i].line, bad[i].want, err);
    }
}

/* the 6-DoF settings as text (tools/params3.h): written and read back to every bit of every field;
 * a text with a value beyond its field, text after the start's numbers, a setting missing, twice
 * or unknown refused at its line */
static void params3_text_round_trips(void **state)
{
    (void)state;
    lslam3_params_t p, q;
    lslam3_params_default(&p);
    p.motion = LSLAM3_MOTION_RIGID;
    p.sigma_v_mps[1] = 0.123456789f;
    p.sigma_w_rps[2] = 3.3e-5f;
    p.gate_chi2 = 11.345678f;
    p.active_slots = 65535;
    p.max_gap_ms = 4000000000u;
    p.kind = LSLAM_FILTER_FASTSLAM2;
    p.sampled_association = 0;
    p.retire_misses = 9;
    p.retire_chi2 = 21.5f;
    p.revisit_min = 5;
    p.revisit_radius_m = 7.25f;
    p.revisit_old_scans = 123;
    p.revisit_young_scans = 45;
    p.promote_hits = 4;
    p.promote_scans = 17;
    p.delete_misses = 6;
    p.view_range_m = 12.5f;
    p.view_az_rad = 1.25f;
    p.view_el_rad = 0.75f;
    p.view_yaw_rad = -2.5f;
    p.view_pitch_rad = 0.375f;
    p.view_margin_m = 0.125f;
    p.p_detect = 0.625f;
    p.p_redetect = 0.25f;
    p.band_new_scans = 7;
    p.band_new_sep_m = 0.375f;
    const float p0[3] = {1.5f, -2.25f, 1e-7f}, R0[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
    static char text[8192];
    const size_t n = params3_text(&p, p0, R0, text, sizeof(text));
    assert_true(n > 100 && n < sizeof(text));
    float q0[3], S0[9];
    char err[512] = "";
    if (params3_parse("t", text, &q, q0, S0, err, sizeof(err)) != 0) fail_msg("refused: %s", err);
    assert_memory_equal(&p, &q, sizeof(p));
    assert_memory_equal(p0, q0, sizeof(p0));
    assert_memory_equal(R0, S0, sizeof(R0));
    static const struct {
        const char *from, *to, *want;
    } bad[] = {
        {"active_slots 65535\n", "active_slots 65536\n", "bad value for 'active_slots': '65536'"},
        {"ci_split 1\n", "ci_split 256\n", "bad value for 'ci_split'"},
        {"start_p 1.5 -2.25 1.00000001e-07\n", "start_p 1.5 -2.25 1e-07 4\n", "bad value for 'start_p'"},
        {"start_R 0 -1 0 1 0 0 0 0 1\n", "start_R 0 -1 0 1 0 0 0 0 1 x\n", "bad value for 'start_R'"},
        {"kind fastslam2\n", "kind fastslam9\n", "bad value for 'kind'"},
        {"gate_chi2 11.3456783\n", "gate_chi2 nan\n", "bad value for 'gate_chi2'"},
        {"gate_chi2 11.3456783\n", "gate_chi2 11.3456783\ngate_chi2 3\n", "'gate_chi2' given twice"},
        {"gate_chi2 11.3456783\n", "gate_chai2 11.3456783\n", "unknown setting 'gate_chai2'"},
        {"gate_chi2 11.3456783\n", "", "the setting 'gate_chi2' is missing"},
        {"promote_hits 4\n", "promote_hits 256\n", "bad value for 'promote_hits': '256'"},
        {"promote_hits 4\n", "promote_hits x\n", "bad value for 'promote_hits': 'x'"},
        {"promote_scans 17\n", "promote_scans 17\npromote_scans 3\n", "'promote_scans' given twice"},
        {"delete_misses 6\n", "delete_misses 300\n", "bad value for 'delete_misses': '300'"},
        {"view_range_m 12.5\n", "view_range_m inf\n", "bad value for 'view_range_m'"},
        {"view_az_rad 1.25\n", "view_az_rad 1.25\nview_az_rad 2\n", "'view_az_rad' given twice"},
        {"p_redetect 0.25\n", "p_redetect x\n", "bad value for 'p_redetect'"},
        {"p_redetect 0.25\n", "p_redetect 0.25\np_redetect 0.5\n", "'p_redetect' given twice"},
        {"band_new_scans 7\n", "band_new_scans 256\n", "bad value for 'band_new_scans': '256'"},
        {"band_new_sep_m 0.375\n", "band_new_sep_m x\n", "bad value for 'band_new_sep_m'"},
    };
    for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
        char *at = strstr(text, bad[i].from);
        if (at == NULL) fail_msg("'%s' not in the text:\n%s", bad[i].from, text);
        static char t2[8400];
        snprintf(t2, sizeof(t2), "%.*s%s%s", (int)(at - text), text, bad[i].to, at + strlen(bad[i].from));
        err[0] = '\0';
        assert_int_not_equal(params3_parse("t", t2, &q, q0, S0, err, sizeof(err)), 0);
        if (strstr(err, bad[i].want) == NULL) fail_msg("expected '%s' in: %s", bad[i].want, err);
    }
    /* a drive recorded before retirement, the revisit registration and the tentative landmarks
     * existed (none of their keys): read, all off */
    {
        static char t3[8400];
        size_t o = 0;
        for (const char *ln = text; *ln != '\0';) {
            const char *e = strchr(ln, '\n');
            const size_t len = e != NULL ? (size_t)(e - ln + 1) : strlen(ln);
            if (strncmp(ln, "retire_misses ", 14) != 0 && strncmp(ln, "retire_chi2 ", 12) != 0 &&
                strncmp(ln, "revisit_", 8) != 0 && strncmp(ln, "promote_", 8) != 0 &&
                strncmp(ln, "delete_misses ", 14) != 0 && strncmp(ln, "view_", 5) != 0 && strncmp(ln, "p_", 2) != 0 &&
                strncmp(ln, "band_", 5) != 0) {
                memcpy(t3 + o, ln, len);
                o += len;
            }
            ln += len;
        }
        t3[o] = '\0';
        assert_true(o < n);
        if (params3_parse("t", t3, &q, q0, S0, err, sizeof(err)) != 0) fail_msg("refused: %s", err);
        lslam3_params_t d;
        lslam3_params_default(&d);
        assert_int_equal(q.retire_misses, 0);
        assert_float_equal(q.retire_chi2, d.retire_chi2, 0);
        assert_int_equal(q.revisit_min, 0);
        assert_float_equal(q.revisit_radius_m, d.revisit_radius_m, 0);
        assert_int_equal(q.revisit_young_scans, d.revisit_young_scans);
        assert_int_equal(q.promote_hits, 1); /* the tentative landmarks' keys absent: off */
        assert_int_equal(q.promote_scans, d.promote_scans);
        assert_int_equal(q.delete_misses, 0); /* the negative evidence's keys absent: off, no view */
        assert_float_equal(q.view_range_m, d.view_range_m, 0);
        assert_float_equal(q.view_az_rad, d.view_az_rad, 0);
        assert_float_equal(q.view_yaw_rad, 0.0f, 0); /* the view along body X */
        assert_float_equal(q.view_pitch_rad, 0.0f, 0);
        assert_float_equal(q.view_margin_m, d.view_margin_m, 0);
        assert_float_equal(q.p_detect, 0.0f, 0); /* the misses in the weights' keys absent: off */
        assert_float_equal(q.p_redetect, 0.0f, 0);
        assert_int_equal(q.band_new_scans, 0); /* the band's new landmarks' keys absent: off */
        assert_float_equal(q.band_new_sep_m, d.band_new_sep_m, 0);
        assert_float_equal(q.gate_chi2, p.gate_chi2, 0);
    }
}

/* --config's one meaning: a name is a file of the configuration folder, a path is itself */
static void config_names_and_files(void **state)
{
    (void)state;
    unsetenv("LSLAM_CONFIG_DIR");
    char path[700], want[700];
    assert_int_equal(conf_resolve("car-park", path, sizeof(path)), 0);
    snprintf(want, sizeof(want), "%s/car-park.conf", conf_dir());
    assert_string_equal(path, want);
    assert_int_equal(conf_resolve("/etc/x/car-park.conf", path, sizeof(path)), 0);
    assert_string_equal(path, "/etc/x/car-park.conf");
    assert_int_equal(conf_resolve("mine.conf", path, sizeof(path)), 0);
    assert_string_equal(path, "mine.conf");
    assert_int_equal(conf_resolve("./live", path, sizeof(path)), 0);
    assert_string_equal(path, "./live");
    assert_int_equal(conf_resolve("car-park", path, 8), -1);
    /* either kind of file through conf_any */
    live_conf_t lc;
    int is_ds = -1;
    char err[512];
    assert_int_equal(conf_resolve("car-park", path, sizeof(path)), 0);
    assert_int_equal(conf_any(path, &lc, &is_ds, err, sizeof(err)), 0);
    assert_int_equal(is_ds, 1);
    assert_int_equal(lc.meta.detector, DETECTOR_REFLECTORS);
    assert_int_equal(lc.particles, 20); /* the live defaults beyond a dataset's keys */
    assert_int_equal(lc.window_ms, 50);
    assert_int_equal(conf_resolve("live", path, sizeof(path)), 0);
    assert_int_equal(conf_any(path, &lc, &is_ds, err, sizeof(err)), 0);
    assert_int_equal(is_ds, 0);
    assert_int_equal(lc.max_updates, 10);
}

/* a drive's settings written as a configuration's lines read back to the same values, to the bit
 * as the filter takes them (floats), the start pose too */
static void drive_settings_round_trip(void **state)
{
    (void)state;
    log_meta_t m;
    memset(&m, 0, sizeof(m));
    m.vehicle = lslam_car_acfr();
    m.vehicle.L_m = 2.7182817f;
    m.sigma_v = 0.1 + 0.2; /* 0.30000000000000004: 17 digits to read back */
    m.sigma_steer = 0.0314159;
    m.sigma_range = 0.2;
    m.sigma_bearing = 0.017453292519943295 * 2.5;
    m.max_range = 33.3;
    m.fov = 2.0943951023931953;
    m.detector = DETECTOR_REFLECTORS;
    lslam_params_t prm;
    lslam_params_default(&prm, LSLAM_FILTER_LSLAM);
    prm.gate_chi2 = 7.5f;
    prm.new_chi2 = 12.25f;
    prm.promote_hits = 3;
    prm.delete_misses = 4;
    prm.promote_scans = 17;
    prm.retire_misses = 6;
    prm.band_new_scans = 4;
    prm.band_new_sep_m = 0.3f; /* not a short decimal in float: 17 digits to read back */
    const double start[3] = {-12.345678901234, 1.0 / 3.0, -3.0};
    char *text = NULL;
    size_t len = 0;
    FILE *fp = open_memstream(&text, &len);
    assert_non_null(fp);
    assert_int_equal(conf_write_drive(fp, &m, &prm, start), 0);
    fclose(fp);
    live_conf_t lc;
    char err[512] = "";
    if (conf_live_text("drive", text, &lc, err, sizeof(err)) != 0) fail_msg("refused: %s\n%s", err, text);
    free(text);
    assert_memory_equal(&lc.meta.vehicle, &m.vehicle, sizeof(m.vehicle));
    /* the values written without a unit's conversion read back to the same double */
    assert_true(lc.meta.sigma_v == m.sigma_v && lc.meta.sigma_range == m.sigma_range);
    assert_true(lc.meta.max_range == m.max_range && lc.start[0] == start[0] && lc.start[1] == start[1]);
    assert_true((float)lc.meta.sigma_v == (float)m.sigma_v && (float)lc.meta.sigma_steer == (float)m.sigma_steer);
    assert_true((float)lc.meta.sigma_range == (float)m.sigma_range);
    assert_true((float)lc.meta.sigma_bearing == (float)m.sigma_bearing);
    assert_true((float)lc.meta.max_range == (float)m.max_range && (float)lc.meta.fov == (float)m.fov);
    assert_true((float)lc.meta.gate_chi2 == prm.gate_chi2 && (float)lc.meta.new_chi2 == prm.new_chi2);
    assert_int_equal(lc.meta.promote_hits, 3);
    assert_int_equal(lc.meta.delete_misses, 4);
    assert_int_equal(lc.meta.has_promote_scans, 1);
    assert_int_equal(lc.meta.promote_scans, 17);
    assert_int_equal(lc.meta.retire_misses, 6);
    assert_int_equal(lc.meta.band_new_scans, 4);
    assert_true((float)lc.meta.band_new_sep_m == prm.band_new_sep_m);
    /* ... and reaches the filter's parameters (a replay runs with the window the drive ran with);
     * a drive without it runs with the filter's default */
    drive_log_t g;
    memset(&g, 0, sizeof(g));
    g.meta = lc.meta;
    lslam_params_t got;
    run_params_for_log(&g, LSLAM_FILTER_FASTSLAM2, 4, &got);
    assert_int_equal(got.promote_scans, 17);
    assert_int_equal(got.promote_hits, 3);
    assert_int_equal(got.retire_misses, 6); /* the drive's retirement reaches the replay's filter */
    assert_int_equal(got.band_new_scans, 4); /* ... and its band's new landmarks */
    assert_true(got.band_new_sep_m == prm.band_new_sep_m);
    g.meta.promote_scans = 0; /* given as 0: never expire, not the default */
    run_params_for_log(&g, LSLAM_FILTER_FASTSLAM2, 4, &got);
    assert_int_equal(got.promote_scans, 0);
    g.meta.has_promote_scans = 0;
    run_params_for_log(&g, LSLAM_FILTER_FASTSLAM2, 4, &got);
    assert_int_equal(got.promote_scans, 40);
    assert_int_equal(lc.meta.detector, DETECTOR_REFLECTORS);
    assert_true((float)lc.start[0] == (float)start[0] && (float)lc.start[1] == (float)start[1] &&
                (float)lc.start[2] == (float)start[2]);
}

/* Each tuning option of run, replay and bench sets its own field and no other (the list here
 * written from the options' help, not from the tool's table) */
#define TUNE_CASE(opt, val, field, want) {opt, val, offsetof(PARAMS_T, field), sizeof(((PARAMS_T *)0)->field), want}
typedef struct {
    const char *opt, *val;
    size_t off, size;
    double want;
} tune_case_t;

static int tune_apply(int dim, const char *opt, const char *val, void *p)
{
    static const cli_opt_t spec[] = {FILTER_TUNING_OPTS};
    char a0[] = "x", a1[64], a2[32];
    snprintf(a1, sizeof(a1), "--%s", opt);
    snprintf(a2, sizeof(a2), "%s", val);
    char *argv[] = {a0, a1, a2, NULL};
    cli_vals_t v;
    if (cli_parse(3, argv, "test", "", spec, sizeof(spec) / sizeof(spec[0]), &v) != 0) return -1;
    const size_t n = sizeof(spec) / sizeof(spec[0]);
    return dim == 2 ? apply_tuning("test", &v, spec, n, p) : apply_tuning3("test", &v, spec, n, p);
}

static void tune_check(int dim, const tune_case_t *c, size_t nc)
{
    for (size_t i = 0; i < nc; i++) {
        union { lslam_params_t p2; lslam3_params_t p3; } got, want;
        memset(&got, 0, sizeof(got));
        if (dim == 2) lslam_params_default(&got.p2, LSLAM_FILTER_LSLAM); else lslam3_params_default(&got.p3);
        memcpy(&want, &got, sizeof(got));
        assert_int_equal(tune_apply(dim, c[i].opt, c[i].val, &got), 0);
        unsigned char *w = (unsigned char *)&want + c[i].off;
        const unsigned char *g = (const unsigned char *)&got + c[i].off;
        if (c[i].size == 1) assert_int_equal(*g, (unsigned)c[i].want);
        else if (c[i].size == 2) { uint16_t u; memcpy(&u, g, 2); assert_int_equal(u, (unsigned)c[i].want); }
        else { float x; memcpy(&x, g, 4); if (fabs((double)x - c[i].want) > 1e-6 * fabs(c[i].want) + 1e-9) fail_msg("--%s: %g", c[i].opt, (double)x); }
        memcpy(w, g, c[i].size);
        if (memcmp(&want, &got, sizeof(got)) != 0) fail_msg("--%s set a field besides its own", c[i].opt);
    }
}

/* the simulators' impairment options: each into its own field, in both dimensions (a 6-DoF
 * scenario takes them, not the planar drive's others); --miss-persist below 1 */
static int sim_apply(int dim, int argc, char **argv, sim_config_t *c, sim3_impair_t *imp)
{
    static const cli_opt_t spec[] = {SIM_DRIVE_OPTS};
    cli_vals_t v;
    const size_t n = sizeof(spec) / sizeof(spec[0]);
    if (cli_parse(argc, argv, "test", "", spec, n, &v) != 0) return -1;
    return dim == 2 ? apply_sim_drive("test", &v, spec, n, c) : apply_sim3_drive("test", &v, spec, n, "3d-noloop", imp);
}

static void sim_options_set_the_impairments(void **state)
{
    (void)state;
    char a0[] = "x", a1[] = "--p-detect", a2[] = "0.8", a3[] = "--miss-persist", a4[] = "0.7", a5[] = "--clutter",
         a6[] = "2", a7[] = "--outliers", a8[] = "0.05,6";
    char *argv[] = {a0, a1, a2, a3, a4, a5, a6, a7, a8, NULL};
    sim_config_t c;
    memset(&c, 0, sizeof(c));
    assert_int_equal(sim_apply(2, 9, argv, &c, NULL), 0);
    assert_true(c.p_detect == 0.8 && c.miss_persist == 0.7 && c.clutter == 2.0 && c.outlier_p == 0.05 &&
                c.outlier_k == 6.0);
    sim3_impair_t imp;
    memset(&imp, 0xff, sizeof(imp));
    assert_int_equal(sim_apply(3, 9, argv, NULL, &imp), 0);
    assert_true(imp.p_detect == 0.8 && imp.miss_persist == 0.7 && imp.clutter == 2.0 && imp.outlier_p == 0.05 &&
                imp.outlier_k == 6.0);
    char b4[] = "1";
    char *bad[] = {a0, a3, b4, NULL};
    assert_int_equal(sim_apply(2, 3, bad, &c, NULL), -1);
    assert_int_equal(sim_apply(3, 3, bad, NULL, &imp), -1);
}

static void tuning_options_set_their_own_fields(void **state)
{
    (void)state;
#define PARAMS_T lslam_params_t
    const tune_case_t planar[] = {
        TUNE_CASE("active", "5", active_slots, 5), TUNE_CASE("window", "77", active_window, 77),
        TUNE_CASE("ess", "0.33", resample_ess_frac, 0.33), TUNE_CASE("slip", "0.25", slip_m2ps, 0.25),
        TUNE_CASE("weigh-ignored", "1", weigh_ignored, 1), TUNE_CASE("promote", "3", promote_hits, 3),
        TUNE_CASE("delete-misses", "4", delete_misses, 4), TUNE_CASE("weigh-misses", "0.6", p_detect, 0.6),
        TUNE_CASE("redetect", "0.25", p_redetect, 0.25),
        TUNE_CASE("promote-scans", "9", promote_scans, 9), TUNE_CASE("retire", "6", retire_misses, 6),
        TUNE_CASE("retire-chi2", "12.5", retire_chi2, 12.5), TUNE_CASE("max-updates", "7", max_updates, 7),
        TUNE_CASE("band-new", "5", band_new_scans, 5),
        TUNE_CASE("standstill", "0.05", standstill_mps, 0.05),
        TUNE_CASE("standstill-rate", "0.02", standstill_rps, 0.02),
    };
#undef PARAMS_T
    tune_check(2, planar, sizeof(planar) / sizeof(planar[0]));
#define PARAMS_T lslam3_params_t
    const tune_case_t six[] = {
        TUNE_CASE("active", "5", active_slots, 5), TUNE_CASE("window", "77", active_window, 77),
        TUNE_CASE("max-updates", "7", max_updates, 7), TUNE_CASE("ess", "0.33", resample_ess_frac, 0.33),
        TUNE_CASE("retire", "6", retire_misses, 6), TUNE_CASE("retire-chi2", "12.5", retire_chi2, 12.5),
        TUNE_CASE("revisit", "4", revisit_min, 4), TUNE_CASE("promote", "3", promote_hits, 3),
        TUNE_CASE("promote-scans", "9", promote_scans, 9), TUNE_CASE("delete-misses", "4", delete_misses, 4),
        TUNE_CASE("weigh-misses", "0.7", p_detect, 0.7), TUNE_CASE("view-range", "25", view_range_m, 25),
        TUNE_CASE("redetect", "0.3", p_redetect, 0.3), TUNE_CASE("band-new", "6", band_new_scans, 6),
        TUNE_CASE("view-az-deg", "90", view_az_rad, 0.5 * M_PI), TUNE_CASE("view-el-deg", "30", view_el_rad, M_PI / 6.0),
        TUNE_CASE("view-yaw-deg", "-135", view_yaw_rad, -0.75 * M_PI),
        TUNE_CASE("view-pitch-deg", "20", view_pitch_rad, M_PI / 9.0), TUNE_CASE("view-margin", "0.15", view_margin_m, 0.15),
    };
#undef PARAMS_T
    tune_check(3, six, sizeof(six) / sizeof(six[0]));
    /* --band-sep beside --band-new: both fields set, nothing else; alone (even where the drive
     * has the band on), or with --band-new 0, refused (as a file's band_new_sep_m without
     * band_new_scans) */
    static const cli_opt_t spec[] = {FILTER_TUNING_OPTS};
    const size_t ns = sizeof(spec) / sizeof(spec[0]);
    for (int dim = 2; dim <= 3; dim++) {
        for (int c = 0; c < 3; c++) {
            char a0[] = "x", a1[] = "--band-sep", a2[] = "0.75", a3[] = "--band-new", a4[8];
            snprintf(a4, sizeof(a4), "%s", c == 2 ? "0" : "6");
            char *argv[] = {a0, a1, a2, a3, a4, NULL};
            cli_vals_t v;
            assert_int_equal(cli_parse(c == 0 ? 3 : 5, argv, "test", "", spec, ns, &v), 0);
            union { lslam_params_t p2; lslam3_params_t p3; } got, want;
            memset(&got, 0, sizeof(got));
            if (dim == 2) lslam_params_default(&got.p2, LSLAM_FILTER_LSLAM); else lslam3_params_default(&got.p3);
            if (c == 0) { /* the drive's band on */
                if (dim == 2) got.p2.band_new_scans = 5; else got.p3.band_new_scans = 5;
            }
            memcpy(&want, &got, sizeof(got));
            const int rc = dim == 2 ? apply_tuning("test", &v, spec, ns, &got.p2) : apply_tuning3("test", &v, spec, ns, &got.p3);
            assert_int_equal(rc, c == 1 ? 0 : -1);
            if (c != 1) continue;
            if (dim == 2) {
                assert_true(got.p2.band_new_scans == 6 && got.p2.band_new_sep_m == 0.75f);
                want.p2.band_new_scans = 6;
                want.p2.band_new_sep_m = 0.75f;
            } else {
                assert_true(got.p3.band_new_scans == 6 && got.p3.band_new_sep_m == 0.75f);
                want.p3.band_new_scans = 6;
                want.p3.band_new_sep_m = 0.75f;
            }
            assert_memory_equal(&want, &got, sizeof(got));
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(shipped_files_load),
        cmocka_unit_test(tuning_options_set_their_own_fields),
        cmocka_unit_test(sim_options_set_the_impairments),
        cmocka_unit_test(bad_files_name_file_and_line),
        cmocka_unit_test(live_file_limits),
        cmocka_unit_test(live3_file),
        cmocka_unit_test(live_joint_compat),
        cmocka_unit_test(params3_text_round_trips),
        cmocka_unit_test(config_names_and_files),
        cmocka_unit_test(drive_settings_round_trip),
    };
    return cmocka_run_group_tests_name("conf", tests, tmpdir_setup, tmpdir_teardown);
}
