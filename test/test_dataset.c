/* The real-data tools: readers on the real files (counts, units, time base), malformed copies
 * refused with FILE:LINE, the tree detector against the reference detections, the GPS outlier
 * rule and the evaluation's rigid alignment. Reads the data in place ($LSLAM_DATA). */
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
#include "dataset.h"
#include "eval.h"
#include "run.h"

#include "tmpdir.h"

static int g_have_data;

/* the tests need the real datasets; where the data root does not exist at all they are skipped
 * (and counted as skipped by test/run_tests.sh), a missing or broken file inside it fails */
#define NEED_DATA()                                                                                \
    do {                                                                                           \
        if (!g_have_data) {                                                                        \
            print_message("SKIP: no data root at %s (set LSLAM_DATA)\n", conf_data_root());          \
            skip();                                                                                \
        }                                                                                          \
    } while (0)

static int setup(void **state)
{
    char p[4096];
    snprintf(p, sizeof(p), "%s/victoria_park", conf_data_root());
    g_have_data = access(p, F_OK) == 0;
    snprintf(p, sizeof(p), "%s/car_park", conf_data_root());
    g_have_data = g_have_data && access(p, F_OK) == 0;
    return tmpdir_setup(state);
}

static void car_park_reader(void **state)
{
    (void)state;
    NEED_DATA();
    drive_log_t g;
    dataset_info_t info;
    char err[1024];
    assert_int_equal(dataset_load("car-park", NULL, &g, &info, err, sizeof(err)), 0);
    assert_int_equal(info.controls, 5001);
    assert_int_equal(info.scans, 586);
    assert_int_equal(info.scans_raw, 586);
    assert_int_equal(g.n_gps, 626);
    assert_int_equal(g.n_lm, 15);
    /* time in integer microseconds from the log: first odometry sample at 45.024 s */
    assert_int_equal(g.ev[0].t_us, 45024000);
    assert_int_equal(g.ev[0].kind, 'C');
    assert_true(fabs(g.ev[0].u1 - 0.27600868) < 1e-6);
    /* reflectors: about 1.6 detected per scan (960 over 586 scans) */
    const double per_scan = (double)info.features_raw / (double)info.scans;
    assert_true(per_scan > 1.3 && per_scan < 2.0);
    /* the start pose fit: a few cm on the kinematic GPS, heading from the DR fit */
    assert_true(info.start_fit_m < 0.1);
    assert_true(fabs(g.meta.start_x - 5.10) < 0.3 && fabs(g.meta.start_y - 4.20) < 0.3);
    assert_int_equal(info.gps_dropped, 0);
    assert_int_equal(info.features_dropped, 0);
    /* --duration keeps a prefix */
    dataset_opts_t o;
    memset(&o, 0, sizeof(o));
    o.duration_s = 10.0;
    drive_log_t h;
    assert_int_equal(dataset_load("car-park", &o, &h, &info, err, sizeof(err)), 0);
    assert_true(h.ev[h.n_ev - 1].t_us <= 45024000 + 10000000);
    assert_true(info.scans > 40 && info.scans < 60);
    log_free(&g);
    log_free(&h);
}

static void victoria_park_reader(void **state)
{
    (void)state;
    NEED_DATA();
    drive_log_t g;
    dataset_info_t info;
    char err[1024];
    assert_int_equal(dataset_load("victoria-park", NULL, &g, &info, err, sizeof(err)), 0);
    assert_int_equal(info.controls, 61945);
    assert_int_equal(info.scans, 7249);
    assert_int_equal(info.scans_raw, 2000);
    assert_int_equal(info.scans_reference, 5249);
    assert_int_equal(g.n_gps, 4466);
    /* the reference detections of scans 2001.. (52974 in all, 17117 of them in scans 1..2000) */
    assert_int_equal(info.features_reference, 52974 - 17117);
    /* events in time order, first scan at 21819 ms */
    int64_t last = INT64_MIN;
    int64_t first_scan = -1;
    for (size_t i = 0; i < g.n_ev; i++) {
        assert_true(g.ev[i].t_us >= last);
        last = g.ev[i].t_us;
        if (first_scan < 0 && g.ev[i].kind == 'O') first_scan = g.ev[i].t_us;
    }
    assert_int_equal(first_scan, 21819000);
    /* bearings in the vehicle frame, inside the 180 deg view */
    for (size_t i = 0; i < g.n_obs; i++) {
        assert_true(fabsf(g.obs[i].bearing_rad) <= 1.5708f + 1e-3f);
        assert_true(g.obs[i].range_m > 0.0f);
    }
    /* reference only: the same scans, all with the published detections */
    dataset_opts_t o;
    memset(&o, 0, sizeof(o));
    o.source = DETECT_REFERENCE;
    o.duration_s = 100;
    drive_log_t h;
    assert_int_equal(dataset_load("victoria-park", &o, &h, &info, err, sizeof(err)), 0);
    assert_int_equal(info.scans_raw, 0);
    log_free(&g);
    log_free(&h);
}

/* A miniature data root of our own in g_dir (no real dataset needed): both datasets' files in
 * their formats, a 20 s drive at 2 m/s straight along x with GPS along it; Victoria Park with 3
 * raw laser scans (no return) and reference detections of one tree at (30, 5) in the rest; the
 * Car Park with laser scans (no return) and three beacons. */
static void write_file(const char *rel, const char *body)
{
    char path[512], cmd[700];
    snprintf(path, sizeof(path), "%s/%s", g_dir, rel);
    snprintf(cmd, sizeof(cmd), "mkdir -p \"$(dirname %s)\"", path);
    assert_int_equal(system(cmd), 0);
    tmpdir_write(g_dir, rel, body);
}

static char *sbuf(size_t *len)
{
    *len = 0;
    char *b = malloc(1 << 22);
    assert_non_null(b);
    b[0] = '\0';
    return b;
}
#define ADD(buf, len, ...) ((len) += (size_t)snprintf((buf) + (len), (1u << 22) - (len), __VA_ARGS__))

static void fake_root(void)
{
    char cmd[600];
    snprintf(cmd, sizeof(cmd), "rm -rf %s/victoria_park %s/car_park", g_dir, g_dir);
    assert_int_equal(system(cmd), 0);
    size_t n;
    char *b = sbuf(&n);
    /* Victoria Park: times in ms; controls every 25 ms from 1000 ms, scans every 200 ms */
    for (int k = 0; k <= 800; k++) ADD(b, n, "%d 2.0 0.0\n", 1000 + 25 * k);
    write_file("victoria_park/text_from_mat/aa3_dr.txt", b);
    n = 0;
    for (int k = 1; k <= 100; k++) ADD(b, n, "%d %d\n", k, 1000 + 200 * k);
    write_file("victoria_park/text_from_mat/aa3_lsr2_scan_times.txt", b);
    n = 0;
    for (int k = 1; k <= 3; k++) {
        ADD(b, n, "%d %d", k, 1000 + 200 * k);
        for (int i = 0; i < 361; i++) ADD(b, n, " 8191");
        ADD(b, n, "\n");
    }
    write_file("victoria_park/zaragoza_first2000_scans/sick_first2000_raw_uint16.txt", b);
    n = 0;
    for (int k = 4; k <= 100; k++) {
        const double x = 2.0 * 0.2 * k, dx = 30.0 - x, dy = 5.0;
        if (dx > 1.0) ADD(b, n, "%d %d %.5f %.5f 0.3\n", k, 1000 + 200 * k, hypot(dx, dy), atan2(dy, dx) + M_PI / 2);
    }
    write_file("victoria_park/derived_detections/zt_detections.txt", b);
    n = 0;
    for (int k = 0; k <= 100; k++) ADD(b, n, "%d %.3f 0.0\n", 1000 + 200 * k, 2.0 * 0.2 * k);
    write_file("victoria_park/text_from_mat/aa3_gpsx.txt", b);
    /* Car Park: times in s */
    n = 0;
    for (int k = 0; k <= 800; k++) ADD(b, n, "%.3f 2.0 0.0\n", 45.0 + 0.025 * k);
    write_file("car_park/text/carpark_dr.txt", b);
    size_t m;
    char *c = sbuf(&m);
    n = 0;
    for (int k = 1; k <= 100; k++) {
        ADD(b, n, "%.3f", 45.0 + 0.2 * k);
        ADD(c, m, "%.3f", 45.0 + 0.2 * k);
        for (int i = 0; i < 361; i++) {
            ADD(b, n, " 81.91");
            ADD(c, m, " 0");
        }
        ADD(b, n, "\n");
        ADD(c, m, "\n");
    }
    write_file("car_park/text/carpark_laser_range_m.txt", b);
    write_file("car_park/text/carpark_laser_intensity.txt", c);
    n = 0;
    for (int k = 0; k <= 100; k++) ADD(b, n, "%.3f %.3f 0.0\n", 45.0 + 0.2 * k, 2.0 * 0.2 * k);
    write_file("car_park/text/carpark_gps.txt", b);
    write_file("car_park/text/carpark_beacons.txt", "10.0 5.0\n20.0 -5.0\n30.0 4.0\n");
    free(b);
    free(c);
}

static int load_fake(const char *name, drive_log_t *g, dataset_info_t *info, char *err, size_t errlen)
{
    dataset_opts_t o;
    memset(&o, 0, sizeof(o));
    o.root = g_dir;
    err[0] = '\0';
    return dataset_load(name, &o, g, info, err, errlen);
}

/* the miniature root with file `rel` replaced by `body`: the load fails naming file and line */
static void expect_load_error(const char *name, const char *rel, const char *body, const char *needle)
{
    fake_root();
    write_file(rel, body);
    drive_log_t g;
    dataset_info_t info;
    char err[1024];
    assert_int_not_equal(load_fake(name, &g, &info, err, sizeof(err)), 0);
    if (strstr(err, needle) == NULL) {
        print_error("%s: error '%s' does not contain '%s'\n", rel, err, needle);
        fail();
    }
    assert_null(g.ev); /* nothing half-read is handed out */
}

/* the readers on files of their own: the miniature root loads (what was written is what is read),
 * and a malformed copy of each file is refused with its name and line */
static void malformed_copies_name_file_and_line(void **state)
{
    (void)state;
    drive_log_t g;
    dataset_info_t info;
    char err[1024];
    fake_root();
    assert_int_equal(load_fake("victoria-park", &g, &info, err, sizeof(err)), 0);
    assert_int_equal(info.controls, 801);
    assert_int_equal(info.scans, 100);
    assert_int_equal(info.scans_raw, 3);
    assert_int_equal(info.scans_reference, 97);
    assert_int_equal(g.n_gps, 101);
    assert_true(info.features_reference > 50);
    log_free(&g);
    assert_int_equal(load_fake("car-park", &g, &info, err, sizeof(err)), 0);
    assert_int_equal(info.controls, 801);
    assert_int_equal(info.scans, 100);
    assert_int_equal(g.n_lm, 3);
    assert_int_equal(g.n_gps, 101);
    log_free(&g);
    /* Victoria Park */
    const char *dr = "victoria_park/text_from_mat/aa3_dr.txt";
    expect_load_error("victoria-park", dr, "1000 2.0 0.0\n1025 2.0\n", "aa3_dr.txt:2: 2 numbers, expected 3");
    expect_load_error("victoria-park", dr, "1000 2.0 0.0\n999 2.0 0.0\n", "aa3_dr.txt:2: time goes backwards");
    expect_load_error("victoria-park", dr, "1000 2.0 0.0\n1025 inf 0.0\n", "aa3_dr.txt:2: field 2 is not a finite number");
    const char *st = "victoria_park/text_from_mat/aa3_lsr2_scan_times.txt";
    expect_load_error("victoria-park", st, "1 1200\n3 1400\n", "aa3_lsr2_scan_times.txt:2: scan indices must be 1, 2, 3");
    expect_load_error("victoria-park", st, "1 1200\n2 1100\n", "aa3_lsr2_scan_times.txt:2: time goes backwards");
    const char *zt = "victoria_park/derived_detections/zt_detections.txt";
    expect_load_error("victoria-park", zt, "5 2000 10.0 1.5 0.3\n500 2000 10.0 1.5 0.3\n",
                      "zt_detections.txt:2: scan index outside the scan-time list");
    expect_load_error("victoria-park", zt, "9 2800 10.0 1.5 0.3\n5 2000 10.0 1.5 0.3\n",
                      "zt_detections.txt:2: scan indices go backwards");
    expect_load_error("victoria-park", zt, "5 2000 -1.0 1.5 0.3\n", "zt_detections.txt:1: range must be > 0");
    expect_load_error("victoria-park", zt, "5 2000 10.0 1.5\n", "zt_detections.txt:1: 4 numbers, expected 5");
    const char *raw = "victoria_park/zaragoza_first2000_scans/sick_first2000_raw_uint16.txt";
    expect_load_error("victoria-park", raw, "1 1200 8191 8191\n", "sick_first2000_raw_uint16.txt:1: 4 numbers, expected 363");
    const char *gps = "victoria_park/text_from_mat/aa3_gpsx.txt";
    expect_load_error("victoria-park", gps, "1000 0 0\n900 1 0\n", "aa3_gpsx.txt:2: time goes backwards");
    /* Car Park */
    const char *cdr = "car_park/text/carpark_dr.txt";
    expect_load_error("car-park", cdr, "45.0 2.0 0.27\n45.025 2.0\n", "carpark_dr.txt:2: 2 numbers, expected 3");
    expect_load_error("car-park", cdr, "45.0 2.0 0.27\n44.0 2.0 0.27\n", "carpark_dr.txt:2: time goes backwards");
    expect_load_error("car-park", cdr, "45.0 2.0 0.27\n45.1 nan 0.27\n", "carpark_dr.txt:2: field 2 is not a finite number");
    expect_load_error("car-park", cdr, "45.0 2.0 0.27\n45.1 2.0x 0.27\n", "carpark_dr.txt:2: field 2 is not a number");
    expect_load_error("car-park", cdr, "45.0 2.0 0.27\n45.1 2.0 3.0\n", "carpark_dr.txt:2: speed or steering out of range");
    expect_load_error("car-park", cdr, "", "carpark_dr.txt: no records");
    expect_load_error("car-park", "car_park/text/carpark_laser_range_m.txt", "45.103 1 2 3\n",
                      "carpark_laser_range_m.txt:1: 4 numbers, expected 362");
    {
        /* a range of 81.92 m: one count past the 13 bits (it would spill into the intensity) */
        char line[4000];
        size_t k = (size_t)snprintf(line, sizeof(line), "45.200 81.92");
        for (int i = 1; i < 361; i++) k += (size_t)snprintf(line + k, sizeof(line) - k, " 81.91");
        snprintf(line + k, sizeof(line) - k, "\n");
        expect_load_error("car-park", "car_park/text/carpark_laser_range_m.txt", line,
                          "carpark_laser_range_m.txt:1: beam range must be in [0, 81.91] m");
        k = (size_t)snprintf(line, sizeof(line), "45.200 100");
        for (int i = 1; i < 361; i++) k += (size_t)snprintf(line + k, sizeof(line) - k, " 0");
        snprintf(line + k, sizeof(line) - k, "\n");
        expect_load_error("car-park", "car_park/text/carpark_laser_intensity.txt", line,
                          "carpark_laser_intensity.txt:1: intensity must be a multiple of 8192 below 65536");
    }
    expect_load_error("car-park", "car_park/text/carpark_gps.txt", "45.0 1 2\n44.0 1 2\n",
                      "carpark_gps.txt:2: time goes backwards");
    dataset_opts_t o;
    memset(&o, 0, sizeof(o));
    o.root = "/nonexistent";
    assert_int_not_equal(dataset_load("car-park", &o, &g, &info, err, sizeof(err)), 0);
    assert_non_null(strstr(err, "cannot read /nonexistent/car_park/text/carpark_dr.txt"));
    assert_int_not_equal(dataset_load("victoria-park", &o, &g, &info, err, sizeof(err)), 0);
    assert_non_null(strstr(err, "cannot read /nonexistent/victoria_park/text_from_mat/aa3_dr.txt"));
    assert_int_not_equal(dataset_load("nowhere", NULL, &g, &info, err, sizeof(err)), 0);
    assert_non_null(strstr(err, "unknown dataset"));
}

static void tree_detector_against_reference(void **state)
{
    (void)state;
    NEED_DATA();
    /* issue 3's bar is 98 % found and at most 2 % extra; the detector reproduces detectTreesI16
     * (measured on all 2000 raw scans: 100 % found, 0 extra), so this asserts the exact
     * agreement on the first 300: every reference tree found, no extra detection. Match rule:
     * half a beam in bearing, 5 cm in range. */
    detector_check_t c;
    char err[1024];
    assert_int_equal(dataset_detector_check(NULL, 300, 0.05, 0.25 * M_PI / 180.0, &c, NULL, err, sizeof(err)), 0);
    assert_int_equal(c.scans, 300);
    assert_true(c.reference > 1500);
    assert_int_equal(c.found, c.reference);
    assert_int_equal(c.extra, 0);
    /* the found ones agree to float rounding with detectTreesI16's double arithmetic */
    assert_true(c.max_range_diff < 1e-3 && c.max_bearing_diff < 1e-4 && c.max_size_diff < 1e-3);
}

static void gps_outlier_rule(void **state)
{
    (void)state;
    /* a 5 Hz track on a circle of 20 m radius at 3 m/s, with two jumps of 5 m and one of 1 m */
    log_fix_t f[200];
    for (int i = 0; i < 200; i++) {
        const double t = 0.2 * i, a = 3.0 * t / 20.0;
        f[i].t_us = (int64_t)llround(t * 1e6);
        f[i].x = 20.0 * cos(a);
        f[i].y = 20.0 * sin(a);
        f[i].valid = 1;
    }
    f[50].x += 5.0;
    f[120].y -= 5.0;
    f[150].x += 1.0;
    assert_int_equal(dataset_gps_outliers(f, 200, 5.0, 2.0), 2);
    assert_int_equal(f[50].valid, 0);
    assert_int_equal(f[120].valid, 0);
    assert_int_equal(f[150].valid, 1);
    assert_int_equal(f[49].valid, 1);
}

static void rigid_alignment(void **state)
{
    (void)state;
    /* an estimate = the GPS path rotated by 0.3 rad and shifted: aligned error 0, raw error known */
    log_fix_t g[50];
    int64_t t[50];
    double e[50][3];
    const double c = cos(0.3), s = sin(0.3);
    for (int i = 0; i < 50; i++) {
        g[i].t_us = t[i] = 1000000LL * i;
        g[i].x = 2.0 * i;
        g[i].y = 0.05 * i * i;
        g[i].valid = 1;
        e[i][0] = c * g[i].x - s * g[i].y + 3.0;
        e[i][1] = s * g[i].x + c * g[i].y - 1.0;
        e[i][2] = 0;
    }
    eval_path_t ep;
    assert_int_equal(eval_path_gps(g, 50, t, (const double(*)[3])e, 50, EVAL_MAX_GAP_US, &ep), 0);
    assert_int_equal(ep.n, 50);
    assert_true(ep.aligned_mean < 1e-9);
    assert_true(ep.raw_mean > 3.0);
    assert_true(fabs(atan2(ep.R[2], ep.R[0]) + 0.3) < 1e-9);
    /* the map comes along with the same transform */
    log_landmark_t lm[1] = {{10.0, 5.0, 0}};
    const double m[1][2] = {{c * 10.0 - s * 5.0 + 3.0, s * 10.0 + c * 5.0 - 1.0}};
    size_t matched = 0;
    assert_true(eval_map(lm, 1, m, 1, ep.R, ep.t, 3.0, &matched) < 1e-9);
    assert_int_equal(matched, 1);
    /* too few overlapping fixes: refused */
    assert_int_equal(eval_path_gps(g, 2, t, (const double(*)[3])e, 50, EVAL_MAX_GAP_US, &ep), -1);
}

/* a path with a hole of 3 s between two samples (the smoothers' nodes skip scans without
 * observations): the GPS fixes inside it are left out and counted, not compared with a straight
 * line across the hole; a hole of exactly the limit is still interpolated */
static void no_interpolation_across_a_gap(void **state)
{
    (void)state;
    enum { N = 40 };
    log_fix_t g[N];
    int64_t t[N];
    double e[N][3];
    size_t n = 0;
    for (int i = 0; i < N; i++) {
        /* GPS every 0.5 s on a path that turns a corner inside the hole (t in (10, 13) s) */
        g[i].t_us = 500000LL * i;
        g[i].x = g[i].t_us < 11500000 ? 0.5 * g[i].t_us * 1e-6 : 5.75;
        g[i].y = g[i].t_us < 11500000 ? 0.0 : 0.5 * (g[i].t_us - 11500000) * 1e-6;
        g[i].valid = 1;
        /* the estimate: exact, at the same times, none inside the hole */
        if (g[i].t_us > 10000000 && g[i].t_us < 13000000) continue;
        t[n] = g[i].t_us;
        e[n][0] = g[i].x;
        e[n][1] = g[i].y;
        e[n][2] = 0;
        n++;
    }
    eval_path_t ep;
    assert_int_equal(eval_path_gps(g, N, t, (const double(*)[3])e, n, EVAL_MAX_GAP_US, &ep), 0);
    assert_int_equal(ep.left_out, 5); /* 10.5 .. 12.5 s */
    assert_int_equal(ep.n, N - 5);
    assert_true(ep.aligned_mean < 1e-9 && ep.raw_max < 1e-9);
    /* interpolated across it (no limit), the corner is cut: an error that is the hole's */
    assert_int_equal(eval_path_gps(g, N, t, (const double(*)[3])e, n, INT64_MAX, &ep), 0);
    assert_int_equal(ep.left_out, 0);
    assert_true(ep.raw_max > 0.3);
    /* a limit of exactly the hole (3 s) still interpolates it */
    assert_int_equal(eval_path_gps(g, N, t, (const double(*)[3])e, n, 3000000, &ep), 0);
    assert_int_equal(ep.left_out, 0);
}

/* OSPA against its definition: the closed cases, and the assignment against every permutation of
 * small random sets (the brute-force minimum) */
/* points of dim coordinates, row-major */
static double ospa_brute_d(const double *a, size_t m, const double *b, size_t n, int dim, double c, double p)
{
    if (m > n) return ospa_brute_d(b, n, a, m, dim, c, p);
    size_t idx[8];
    for (size_t i = 0; i < n; i++) idx[i] = i;
    double best = INFINITY;
    for (;;) {
        double s = 0.0;
        for (size_t i = 0; i < m; i++) {
            double d2 = 0.0;
            for (int q = 0; q < dim; q++) d2 += pow(a[(size_t)dim * i + q] - b[(size_t)dim * idx[i] + q], 2);
            const double d = sqrt(d2);
            s += pow(d < c ? d : c, p);
        }
        best = s < best ? s : best;
        size_t i = n - 1;
        while (i > 0 && idx[i - 1] >= idx[i]) i--;
        if (i == 0) break;
        size_t j = n - 1;
        while (idx[j] <= idx[i - 1]) j--;
        size_t t = idx[i - 1];
        idx[i - 1] = idx[j];
        idx[j] = t;
        for (size_t l = i, r = n - 1; l < r; l++, r--) {
            t = idx[l];
            idx[l] = idx[r];
            idx[r] = t;
        }
    }
    return pow((best + pow(c, p) * (double)(n - m)) / (double)n, 1.0 / p);
}

static double ospa_brute(const double (*a)[2], size_t m, const double (*b)[2], size_t n, double c, double p)
{
    return ospa_brute_d(&a[0][0], m, &b[0][0], n, 2, c, p);
}

static void ospa_is_its_definition(void **state)
{
    (void)state;
    const double X[2][2] = {{0, 0}, {10, 0}};
    const double same[2][2] = {{10, 0}, {0, 0}};
    const double shifted[2][2] = {{0.3, 0}, {10.3, 0}};
    const double one[1][2] = {{0, 0}};
    const double extra[3][2] = {{0, 0}, {10, 0}, {50, 50}};
    assert_true(fabs(eval_ospa(X, 2, same, 2, 1.0, 2.0)) < 1e-12);
    assert_true(fabs(eval_ospa(X, 2, shifted, 2, 1.0, 2.0) - 0.3) < 1e-12);
    assert_true(fabs(eval_ospa(X, 2, one, 1, 1.0, 2.0) - 1.0 / sqrt(2.0)) < 1e-12); /* one missing */
    assert_true(fabs(eval_ospa(X, 2, extra, 3, 1.0, 2.0) - 1.0 / sqrt(3.0)) < 1e-12); /* one false */
    assert_true(fabs(eval_ospa(X, 2, shifted, 2, 0.2, 2.0) - 0.2) < 1e-12);           /* cut at c */
    assert_true(isnan(eval_ospa(X, 0, one, 0, 1.0, 2.0)));
    /* random sets of up to 6 against the brute-force assignment, p 1 and 2 */
    uint64_t s = 12345;
    for (int trial = 0; trial < 300; trial++) {
        double a[6][2], b[6][2];
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        const size_t m = (size_t)(s >> 60) % 6 + 1, n = (size_t)(s >> 56) % 6 + 1;
        for (size_t i = 0; i < 6; i++) {
            for (int d = 0; d < 2; d++) {
                s = s * 6364136223846793005ull + 1442695040888963407ull;
                a[i][d] = (double)(s >> 40) / (double)(1ull << 24) * 3.0;
                s = s * 6364136223846793005ull + 1442695040888963407ull;
                b[i][d] = (double)(s >> 40) / (double)(1ull << 24) * 3.0;
            }
        }
        const double p = trial % 2 ? 1.0 : 2.0;
        const double h = eval_ospa((const double(*)[2])a, m, (const double(*)[2])b, n, 1.5, p);
        const double bf = ospa_brute((const double(*)[2])a, m, (const double(*)[2])b, n, 1.5, p);
        if (fabs(h - bf) > 1e-9) fail_msg("trial %d (m %zu, n %zu, p %g): %.12f against %.12f", trial, m, n, p, h, bf);
        /* the 6-DoF maps' OSPA: the same sets lifted to 3-D with a height each, against the
         * brute force in 3-D */
        double a3[18], b3[18];
        for (size_t i = 0; i < 6; i++) {
            s = s * 6364136223846793005ull + 1442695040888963407ull;
            const double za = (double)(s >> 40) / (double)(1ull << 24) * 2.0;
            s = s * 6364136223846793005ull + 1442695040888963407ull;
            const double zb = (double)(s >> 40) / (double)(1ull << 24) * 2.0;
            a3[3 * i] = a[i][0], a3[3 * i + 1] = a[i][1], a3[3 * i + 2] = za;
            b3[3 * i] = b[i][0], b3[3 * i + 1] = b[i][1], b3[3 * i + 2] = zb;
        }
        const double h3 = eval_ospa_d(a3, m, b3, n, 3, 1.5, p), bf3 = ospa_brute_d(a3, m, b3, n, 3, 1.5, p);
        if (fabs(h3 - bf3) > 1e-9) fail_msg("3-D trial %d (m %zu, n %zu, p %g): %.12f against %.12f", trial, m, n, p, h3, bf3);
    }
    /* a 3-D map lifted by 0.25 m: OSPA 0.25 m */
    const double P3[6] = {0, 0, 0, 4, 1, -2}, Q3[6] = {0, 0, 0.25, 4, 1, -1.75};
    assert_true(fabs(eval_ospa_d(P3, 2, Q3, 2, 3, 1.0, 2.0) - 0.25) < 1e-12);
}

/* the association against the truth: a filter landmark stands for the true landmark most of every
 * particle's observations of it were; an observation is right on a landmark standing for its own;
 * the map's surplus split into copies and false landmarks */
static void association_is_judged_by_what_each_landmark_stands_for(void **state)
{
    (void)state;
    const uint32_t U = LSLAM_ID_UNKNOWN;
    /* the heaviest particle's records: landmark 10 for true 1 (5 times), 11 a copy of 1 (2), 10
     * taking true 2 twice (wrong), 12 for true 2 (1), true 3 never used (3), two false
     * detections: one on landmark 13 (which stands for false detections), one unused */
    uint32_t pairs[16][2];
    size_t n = 0;
    for (int i = 0; i < 5; i++) pairs[n][0] = 10, pairs[n++][1] = 1;
    for (int i = 0; i < 2; i++) pairs[n][0] = 11, pairs[n++][1] = 1;
    for (int i = 0; i < 2; i++) pairs[n][0] = 10, pairs[n++][1] = 2;
    pairs[n][0] = 12, pairs[n++][1] = 2;
    for (int i = 0; i < 3; i++) pairs[n][0] = U, pairs[n++][1] = 3;
    pairs[n][0] = 13, pairs[n++][1] = U;
    pairs[n][0] = U, pairs[n++][1] = U;
    const uint32_t map[6] = {10, 11, 12, 13, 99, U}; /* 99: named by no record */
    eval_assoc_t a;
    assert_int_equal(eval_association((const uint32_t(*)[2])pairs, n, NULL, 0, map, 6, &a), 0);
    /* of the 13 observations of true landmarks: 5 + 2 (10, 11 stand for 1) + 1 (12 for 2) right */
    assert_true(fabs(a.right - 8.0 / 13.0) < 1e-12);
    assert_true(fabs(a.clutter_used - 0.5) < 1e-12);
    assert_int_equal(a.copies, 1);   /* 11 beside 10 */
    assert_int_equal(a.false_lm, 1); /* 13 */
    assert_int_equal(a.unjudged, 2); /* 99, and no id */
    /* every particle's records decide what a landmark stands for: with them, 12 is a second
     * record of true 1 (3 to 1 against 2), so the heaviest's one true-2 observation on it is wrong */
    uint32_t every[20][2];
    size_t ne = 0;
    memcpy(every, pairs, n * sizeof(pairs[0]));
    ne = n;
    for (int i = 0; i < 3; i++) every[ne][0] = 12, every[ne++][1] = 1;
    assert_int_equal(eval_association((const uint32_t(*)[2])pairs, n, (const uint32_t(*)[2])every, ne, map, 6, &a), 0);
    assert_true(fabs(a.right - 7.0 / 13.0) < 1e-12);
    assert_int_equal(a.copies, 2); /* 11 and 12 beside 10 */
    /* a tie goes to the lower id: landmark 14 with one record each of true 5 and 4 stands for 4 */
    const uint32_t tie[2][2] = {{14, 5}, {14, 4}};
    assert_int_equal(eval_association(tie, 2, NULL, 0, NULL, 0, &a), 0);
    assert_true(fabs(a.right - 0.5) < 1e-12);
    const uint32_t tie_first[1][2] = {{14, 4}};
    assert_int_equal(eval_association(tie_first, 1, (const uint32_t(*)[2])tie, 2, NULL, 0, &a), 0);
    assert_true(fabs(a.right - 1.0) < 1e-12);
    /* a landmark standing for false detections: true observations on it are wrong, it is false */
    const uint32_t fl[3][2] = {{15, U}, {15, U}, {15, 6}};
    const uint32_t fm[1] = {15};
    assert_int_equal(eval_association(fl, 3, NULL, 0, fm, 1, &a), 0);
    assert_true(fabs(a.right - 0.0) < 1e-12);
    assert_true(fabs(a.clutter_used - 1.0) < 1e-12);
    assert_int_equal(a.false_lm, 1);
    assert_int_equal(a.copies, 0);
    /* all right */
    for (size_t i = 0; i < n; i++) pairs[i][0] = 100 + pairs[i][1];
    assert_int_equal(eval_association((const uint32_t(*)[2])pairs, n, NULL, 0, NULL, 0, &a), 0);
    assert_true(fabs(a.right - 1.0) < 1e-12);
    /* nothing: NaN shares */
    assert_int_equal(eval_association((const uint32_t(*)[2])pairs, 0, NULL, 0, NULL, 0, &a), 0);
    assert_true(isnan(a.right) && isnan(a.clutter_used));
}

static int cmp_dbl(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void aligned_error_statistics(void **state)
{
    (void)state;
    /* an estimate with uneven errors: the std, median and 90 % of the per-fix aligned error are
     * those of the errors recomputed here from the returned fit (nearest-rank quantiles) */
    enum { N = 41 };
    log_fix_t g[N];
    int64_t t[N];
    double e[N][3];
    for (int i = 0; i < N; i++) {
        g[i].t_us = t[i] = 1000000LL * i;
        g[i].x = 2.0 * i;
        g[i].y = 0.05 * i * i;
        g[i].valid = 1;
        e[i][0] = g[i].x + 0.3 * sin(1.7 * i) + (i == 20 ? 4.0 : 0.0);
        e[i][1] = g[i].y + 0.2 * cos(0.9 * i * i);
        e[i][2] = 0;
    }
    eval_path_t ep;
    assert_int_equal(eval_path_gps(g, N, t, (const double(*)[3])e, N, EVAL_MAX_GAP_US, &ep), 0);
    double d[N], s = 0.0, s2 = 0.0;
    for (int i = 0; i < N; i++) {
        const double ax = ep.R[0] * e[i][0] + ep.R[1] * e[i][1] + ep.t[0];
        const double ay = ep.R[2] * e[i][0] + ep.R[3] * e[i][1] + ep.t[1];
        d[i] = hypot(ax - g[i].x, ay - g[i].y);
        s += d[i];
    }
    const double mean = s / N;
    for (int i = 0; i < N; i++) s2 += (d[i] - mean) * (d[i] - mean);
    qsort(d, N, sizeof(double), cmp_dbl);
    assert_true(fabs(ep.aligned_mean - mean) < 1e-12);
    assert_true(fabs(ep.aligned_std - sqrt(s2 / (N - 1))) < 1e-12);
    assert_true(fabs(ep.aligned_median - d[20]) < 1e-12);
    assert_true(fabs(ep.aligned_p90 - d[36]) < 1e-12); /* ceil(0.9 x 41) = 37th */
    assert_true(fabs(ep.aligned_max - d[N - 1]) < 1e-12);
    assert_true(ep.aligned_median < ep.aligned_mean); /* the one 4 m outlier pulls the mean */
}

/* the trace's figures of a particle set (run --trace): the survivors are the distinct parents,
 * whatever their order; the spread weighs each deviation by its particle's weight relative to the
 * heaviest (log weights shifted alike give the same figure), and is NaN with no weight */
static void the_trace_figures_of_a_set(void **state)
{
    (void)state;
    uint8_t seen[6];
    const uint16_t par[6] = {3, 3, 0, 5, 3, 0};
    assert_int_equal(eval_survivors(par, 6, seen), 3);
    const uint16_t ident[6] = {0, 1, 2, 3, 4, 5};
    assert_int_equal(eval_survivors(ident, 6, seen), 6);
    const uint16_t one[6] = {4, 4, 4, 4, 4, 4};
    assert_int_equal(eval_survivors(one, 6, seen), 1);
    const double dev[3] = {1.0, -2.0, 3.0};
    const float lw[3] = {0.0f, (float)log(0.5), (float)log(0.25)};
    const double want = sqrt((1.0 * 1.0 + 0.5 * 4.0 + 0.25 * 9.0) / 1.75);
    assert_float_equal(eval_weighted_rms(dev, lw, 3), want, 1e-6);
    const float shifted[3] = {lw[0] - 40.0f, lw[1] - 40.0f, lw[2] - 40.0f};
    assert_float_equal(eval_weighted_rms(dev, shifted, 3), want, 1e-5);
    const float none[3] = {-INFINITY, -INFINITY, -INFINITY};
    assert_true(isnan(eval_weighted_rms(dev, none, 3)));
}

/* one line of a planar run's trace (run_trace_line), read back: the report's figures in the
 * header's order, the survivors, and the heading spread about the estimate's heading with each
 * difference wrapped - headings either side of +-pi are 0.02 rad apart, not 2 pi */
static void the_trace_line_of_a_planar_set(void **state)
{
    (void)state;
    lslam_filter_t *f = calloc(1, sizeof(*f));
    assert_non_null(f);
    lslam_params_t p;
    lslam_params_default(&p, LSLAM_FILTER_FASTSLAM2);
    p.n_particles = 3;
    const lslam_pose_t start = {0.0f, 0.0f, 0.0f};
    assert_int_equal(lslam_init(f, &p, &start, 1), LSLAM_OK);
    const double ph[3] = {M_PI - 0.01, -M_PI + 0.01, M_PI - 0.03};
    const double w[3] = {1.0, 0.5, 0.25};
    for (int i = 0; i < 3; i++) {
        f->particle[i].pose[2] = (float)ph[i];
        f->pf.logw[i] = (float)log(w[i]);
    }
    double dev[3];
    float lw[3];
    uint16_t par[3];
    uint8_t seen[3];
    const trace_buf_t b = {dev, lw, par, seen};
    lslam_step_report_t rep;
    memset(&rep, 0, sizeof(rep));
    rep.n_obs = 5;
    rep.matched = 7;
    rep.new_landmarks = 2;
    rep.ignored = 1;
    rep.ess = 2.5f;
    rep.resampled = 1;
    FILE *fp = tmpfile();
    assert_non_null(fp);
    run_trace_line(fp, f, 3, 1500000, &rep, (float)(M_PI - 0.01), NAN, &b);
    rewind(fp);
    double t, ess, spread;
    unsigned n_obs, matched, new_lm, ignored, resampled, survivors;
    char nees[16];
    assert_int_equal(fscanf(fp, "%lf %u %u %u %u %lf %u %u %lf %15s", &t, &n_obs, &matched, &new_lm, &ignored, &ess,
                            &resampled, &survivors, &spread, nees),
                     10);
    fclose(fp);
    assert_float_equal(t, 1.5, 1e-9);
    assert_int_equal(n_obs, 5);
    assert_int_equal(matched, 7);
    assert_int_equal(new_lm, 2);
    assert_int_equal(ignored, 1);
    assert_float_equal(ess, 2.5, 1e-6);
    assert_int_equal(resampled, 1);
    assert_int_equal(survivors, 3); /* no step yet: each particle its own parent */
    /* the differences 0, +0.02, -0.02 rad (float headings: about 1e-6 rad of rounding) */
    const double want = sqrt((0.5 * 0.02 * 0.02 + 0.25 * 0.02 * 0.02) / 1.75) * 180.0 / M_PI;
    assert_float_equal(spread, want, 2e-3);
    assert_string_equal(nees, "nan");
    free(f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(car_park_reader),
        cmocka_unit_test(victoria_park_reader),
        cmocka_unit_test(malformed_copies_name_file_and_line),
        cmocka_unit_test(tree_detector_against_reference),
        cmocka_unit_test(gps_outlier_rule),
        cmocka_unit_test(rigid_alignment),
        cmocka_unit_test(no_interpolation_across_a_gap),
        cmocka_unit_test(ospa_is_its_definition),
        cmocka_unit_test(association_is_judged_by_what_each_landmark_stands_for),
        cmocka_unit_test(aligned_error_statistics),
        cmocka_unit_test(the_trace_figures_of_a_set),
        cmocka_unit_test(the_trace_line_of_a_planar_set),
    };
    return cmocka_run_group_tests(tests, setup, tmpdir_teardown);
}
