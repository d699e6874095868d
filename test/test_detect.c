/* The core's feature detectors on synthetic scans: a round trunk is found at its centre with
 * its diameter; occluded, too large, edge and non-compact segments are dropped; reflectors from
 * the intensity bits; bad arguments refused; a full output counted, never overrun. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <string.h>

#include <cmocka.h>

#include "lslam/detect.h"

#define NB 361
#define NO_RETURN 8191u

static lslam_detect_scratch_t g_ws;

static void empty_scan(uint16_t *s)
{
    for (int i = 0; i < NB; i++) s[i] = NO_RETURN;
}

/* ray-trace a disc (centre at range rc, laser-frame angle ac [rad], radius rad) into the scan */
static void add_disc(uint16_t *s, double rc, double ac, double rad)
{
    const double cx = rc * cos(ac), cy = rc * sin(ac);
    for (int i = 0; i < NB; i++) {
        const double a = i * M_PI / 360.0;
        const double dx = cos(a), dy = sin(a);
        const double b = dx * cx + dy * cy;
        const double c = cx * cx + cy * cy - rad * rad;
        const double disc = b * b - c;
        if (disc < 0) continue;
        const double t = b - sqrt(disc);
        const uint16_t cm = (uint16_t)lround(t * 100.0);
        if (cm < (s[i] & 0x1FFFu)) s[i] = cm;
    }
}

static uint16_t run_trees(const uint16_t *s, lslam_feature_t *out, uint16_t max_out, lslam_detect_report_t *rep)
{
    const lslam_scan_format_t fmt = lslam_scan_format_acfr();
    lslam_tree_params_t p;
    lslam_tree_params_default(&p);
    uint16_t n = 0xFFFFu;
    assert_int_equal(lslam_detect_trees(&fmt, &p, s, NB, &g_ws, out, max_out, &n, rep), LSLAM_OK);
    return n;
}

static void trunk_found_at_its_centre(void **state)
{
    (void)state;
    uint16_t s[NB];
    empty_scan(s);
    /* a 0.4 m trunk 10 m away, 30 deg left of ahead (laser frame 120 deg) */
    add_disc(s, 10.0, 120.0 * M_PI / 180.0, 0.2);
    lslam_feature_t f[8];
    lslam_detect_report_t rep;
    const uint16_t n = run_trees(s, f, 8, &rep);
    assert_int_equal(n, 1);
    assert_int_equal(rep.found, 1);
    /* the detector's estimate: half a beam (0.44 deg at 10 m: 8 cm) of quantisation in the width */
    assert_true(fabs(f[0].range_m - 10.0) < 0.1);
    assert_true(fabs(f[0].bearing_rad - 30.0 * M_PI / 180.0) < 0.5 * M_PI / 180.0);
    assert_true(fabs(f[0].size_m - 0.4) < 0.12);
}

static void two_trunks_and_the_rules(void **state)
{
    (void)state;
    uint16_t s[NB];
    lslam_feature_t f[8];
    lslam_detect_report_t rep;
    /* two separate trunks */
    empty_scan(s);
    add_disc(s, 8.0, 60.0 * M_PI / 180.0, 0.15);
    add_disc(s, 15.0, 100.0 * M_PI / 180.0, 0.25);
    assert_int_equal(run_trees(s, f, 8, &rep), 2);
    assert_true(f[0].bearing_rad < f[1].bearing_rad); /* in beam order */
    /* a wall (too large) gives nothing */
    empty_scan(s);
    for (int i = 100; i < 200; i++) s[i] = 1000;
    assert_int_equal(run_trees(s, f, 8, &rep), 0);
    assert_true(rep.too_large + rep.occluded >= 1);
    /* a trunk right in front of a wall 2 m behind: occluded / occluding, dropped */
    empty_scan(s);
    for (int i = 150; i < 210; i++) s[i] = 1200;
    add_disc(s, 10.0, 90.0 * M_PI / 180.0, 0.2);
    assert_int_equal(run_trees(s, f, 8, &rep), 0);
    assert_true(rep.occluded >= 1);
    /* a trunk at the scan's edge (first beams) is dropped */
    empty_scan(s);
    add_disc(s, 10.0, 0.5 * M_PI / 180.0, 0.2);
    assert_int_equal(run_trees(s, f, 8, &rep), 0);
    assert_int_equal(rep.near_edge, 1);
    /* nearer than 1 m: dropped */
    empty_scan(s);
    add_disc(s, 0.9, 90.0 * M_PI / 180.0, 0.1);
    assert_int_equal(run_trees(s, f, 8, &rep), 0);
    /* a slanted flat piece (ranges 5.0 .. 5.6 over 4 beams): not compact */
    empty_scan(s);
    for (int i = 0; i < 4; i++) s[180 + i] = (uint16_t)(500 + 20 * i);
    assert_int_equal(run_trees(s, f, 8, &rep), 0);
    assert_int_equal(rep.not_compact, 1);
    /* beyond 75 m: ignored */
    empty_scan(s);
    add_disc(s, 76.0, 90.0 * M_PI / 180.0, 0.4);
    assert_int_equal(run_trees(s, f, 8, &rep), 0);
}

static void reference_rounding_decides_exact_beam_multiples(void **state)
{
    (void)state;
    /* Victoria Park scan 37, beams 159..165: a trunk at 15.3 m, a no-return beam, a trunk at
     * 28.3 m two beams (exactly 1 deg) further. detectTreesI16 computes 164 pi/360 - 162 pi/360 <
     * 2 pi/360 in double as true and drops the farther one; plain float arithmetic calls the two
     * angles equal and keeps it. */
    uint16_t s[NB];
    empty_scan(s);
    const uint16_t beams[7] = {1538, 1533, 1529, 1542, 8191, 2834, 2834};
    for (int i = 0; i < 7; i++) s[159 + i] = beams[i];
    const lslam_scan_format_t fmt = lslam_scan_format_acfr();
    lslam_tree_params_t p;
    lslam_tree_params_default(&p);
    lslam_feature_t f[8];
    uint16_t n = 0;
    assert_int_equal(p.reference_rounding, 1);
    assert_int_equal(lslam_detect_trees(&fmt, &p, s, NB, &g_ws, f, 8, &n, NULL), LSLAM_OK);
    for (uint16_t i = 0; i < n; i++) assert_true(f[i].range_m < 20.0f); /* the far one is dropped */
    p.reference_rounding = 0;
    assert_int_equal(lslam_detect_trees(&fmt, &p, s, NB, &g_ws, f, 8, &n, NULL), LSLAM_OK);
    int far = 0;
    for (uint16_t i = 0; i < n; i++) far += f[i].range_m > 20.0f;
    assert_int_equal(far, 1);
}

static void full_output_is_counted(void **state)
{
    (void)state;
    uint16_t s[NB];
    empty_scan(s);
    for (int k = 0; k < 5; k++) add_disc(s, 10.0 + 3.0 * k, (40.0 + 25.0 * k) * M_PI / 180.0, 0.15);
    lslam_feature_t f[3];
    lslam_detect_report_t rep;
    assert_int_equal(run_trees(s, f, 2, &rep), 2);
    assert_int_equal(rep.found, 2);
    assert_int_equal(rep.dropped, 3);
    assert_int_equal(run_trees(s, NULL, 0, &rep), 0); /* counting only */
    assert_int_equal(rep.dropped, 5);
}

static void reflectors_from_the_intensity_bits(void **state)
{
    (void)state;
    uint16_t s[NB];
    empty_scan(s);
    /* beacon: beams 100..102 at 5.00, 5.02, 5.04 m with intensity 1..3; a second at 25 m */
    s[100] = (uint16_t)(500u | (1u << 13));
    s[101] = (uint16_t)(502u | (3u << 13));
    s[102] = (uint16_t)(504u | (1u << 13));
    s[250] = (uint16_t)(2500u | (2u << 13));
    s[300] = (uint16_t)(3500u | (2u << 13)); /* beyond 30 m */
    s[40] = (uint16_t)(50u | (2u << 13));    /* nearer than 1 m */
    s[200] = 700u;                           /* a plain return */
    const lslam_scan_format_t fmt = lslam_scan_format_acfr();
    lslam_reflector_params_t p;
    lslam_reflector_params_default(&p);
    lslam_feature_t f[8];
    uint16_t n = 0;
    lslam_detect_report_t rep;
    assert_int_equal(lslam_detect_reflectors(&fmt, &p, s, NB, f, 8, &n, &rep), LSLAM_OK);
    assert_int_equal(n, 2);
    assert_true(fabs(f[0].range_m - 5.02f) < 1e-4f);
    assert_true(fabs(f[0].bearing_rad - (101.0 * M_PI / 360.0 - M_PI / 2)) < 1e-5);
    assert_true(fabs(f[1].range_m - 25.0f) < 1e-4f);
    /* a run of exactly max_beams is one; one beam longer is not a beacon */
    for (int i = 0; i < p.max_beams; i++) s[150 + i] = (uint16_t)(1000u | (1u << 13));
    assert_int_equal(lslam_detect_reflectors(&fmt, &p, s, NB, f, 8, &n, &rep), LSLAM_OK);
    assert_int_equal(n, 3);
    assert_int_equal(rep.too_large, 0);
    s[150 + p.max_beams] = (uint16_t)(1000u | (1u << 13));
    assert_int_equal(lslam_detect_reflectors(&fmt, &p, s, NB, f, 8, &n, &rep), LSLAM_OK);
    assert_int_equal(n, 2);
    assert_int_equal(rep.too_large, 1);
    /* a run longer than max_beams is not a beacon */
    for (int i = 0; i < 30; i++) s[150 + i] = (uint16_t)(1000u | (1u << 13));
    assert_int_equal(lslam_detect_reflectors(&fmt, &p, s, NB, f, 8, &n, &rep), LSLAM_OK);
    assert_int_equal(n, 2);
    assert_int_equal(rep.too_large, 1);
}

static void bad_arguments_are_refused(void **state)
{
    (void)state;
    uint16_t s[NB];
    empty_scan(s);
    const lslam_scan_format_t fmt = lslam_scan_format_acfr();
    lslam_tree_params_t p;
    lslam_tree_params_default(&p);
    lslam_feature_t f[2];
    uint16_t n;
    assert_int_equal(lslam_detect_trees(NULL, &p, s, NB, &g_ws, f, 2, &n, NULL), LSLAM_ERR_ARG);
    assert_int_equal(lslam_detect_trees(&fmt, &p, NULL, NB, &g_ws, f, 2, &n, NULL), LSLAM_ERR_ARG);
    assert_int_equal(lslam_detect_trees(&fmt, &p, s, LSLAM_MAX_BEAMS + 1, &g_ws, f, 2, &n, NULL), LSLAM_ERR_ARG);
    assert_int_equal(lslam_detect_trees(&fmt, &p, s, 1, &g_ws, f, 2, &n, NULL), LSLAM_ERR_ARG);
    assert_int_equal(lslam_detect_trees(&fmt, &p, s, NB, &g_ws, NULL, 2, &n, NULL), LSLAM_ERR_ARG);
    lslam_tree_params_t q = p;
    q.max_range_m = NAN;
    assert_int_equal(lslam_detect_trees(&fmt, &q, s, NB, &g_ws, f, 2, &n, NULL), LSLAM_ERR_ARG);
    lslam_scan_format_t g = fmt;
    g.step_rad = 0.0f;
    assert_int_equal(lslam_detect_trees(&g, &p, s, NB, &g_ws, f, 2, &n, NULL), LSLAM_ERR_ARG);
    lslam_reflector_params_t r;
    lslam_reflector_params_default(&r);
    r.min_intensity = 0;
    assert_int_equal(lslam_detect_reflectors(&fmt, &r, s, NB, f, 2, &n, NULL), LSLAM_ERR_ARG);
    /* an all-zero scan (every beam 0 m) is valid input and gives nothing */
    memset(s, 0, sizeof(s));
    assert_int_equal(lslam_detect_trees(&fmt, &p, s, NB, &g_ws, f, 2, &n, NULL), LSLAM_OK);
    assert_int_equal(n, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(trunk_found_at_its_centre),
        cmocka_unit_test(two_trunks_and_the_rules),
        cmocka_unit_test(reference_rounding_decides_exact_beam_multiples),
        cmocka_unit_test(full_output_is_counted),
        cmocka_unit_test(reflectors_from_the_intensity_bits),
        cmocka_unit_test(bad_arguments_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
