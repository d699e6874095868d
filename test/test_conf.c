/* The configuration files of data/: the shipped ones load with their documented values; a bad
 * file is refused with FILE:LINE and what is wrong (syntax, unknown key, repeated key, value out
 * of range, not a number, missing key, unknown vehicle). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <sys/stat.h>

#include "conf.h"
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
    const lslam_car_t acfr = lslam_car_acfr();
    assert_memory_equal(&m.car, &acfr, sizeof(acfr)); /* the vehicle file is the core's ACFR car */
    assert_float_equal(m.sigma_v, 0.5, 0);
    assert_float_equal(m.sigma_steer, 5.0 * M_PI / 180.0, 1e-15);
    assert_float_equal(m.max_range, 40.0, 0);
    assert_float_equal(m.fov, M_PI, 1e-12);
    assert_int_equal(m.promote_hits, 3);
    assert_int_equal(m.delete_misses, 5);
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
    expect_error(GOOD "max_range_m = 30\n", "t.conf:12: 'max_range_m' again (first set on line 7)");
    expect_error(GOOD "just words\n", "t.conf:12: expected 'key = value'");
    expect_error(GOOD "promote_hits = 0\n", "t.conf:12: promote_hits = 0: must be a whole number in [1, 255]");
    expect_error(GOOD "promote_hits = -3\n", "t.conf:12: promote_hits = -3");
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
    unsetenv("LSLAM_CONFIG_DIR");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(shipped_files_load),
        cmocka_unit_test(bad_files_name_file_and_line),
    };
    return cmocka_run_group_tests_name("conf", tests, tmpdir_setup, tmpdir_teardown);
}
