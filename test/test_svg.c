/* The pictures' pieces that a reader could misread: a sweep cell whose interval holds 1 (to its
 * ends) is grey with its interval, not coloured as a result; a path's non-finite point breaks its
 * line (nothing drawn across a gap); each legend swatch is drawn as its series. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "svg.h"
#include "tmpdir.h"

static size_t count(const char *path, const char *needle)
{
    FILE *fp = fopen(path, "r");
    assert_non_null(fp);
    static char buf[1 << 16];
    const size_t n = fread(buf, 1, sizeof(buf) - 1, fp);
    fclose(fp);
    buf[n] = '\0';
    size_t k = 0;
    for (const char *p = buf; (p = strstr(p, needle)) != NULL; p++) k++;
    return k;
}

static void a_cell_whose_interval_holds_1_is_grey(void **state)
{
    (void)state;
    char path[300];
    snprintf(path, sizeof(path), "%s/h.svg", g_dir);
    const char *rows[1] = {"r"};
    const char *cols[5] = {"a", "b", "c", "d", "e"};
    /* below 1, ending at 1, starting at 1, above 1, holding 1 */
    const double v[5] = {0.7, 0.8, 1.2, 1.3, 1.0};
    const double lo[5] = {0.5, 0.6, 1.0, 1.1, 0.1};
    const double hi[5] = {0.9, 1.0, 1.5, 1.6, 9.0};
    assert_int_equal(svg_heatmap(path, "t", rows, 1, cols, 5, v, lo, hi, NULL), 0);
    assert_int_equal(count(path, "fill=\"#e8e8e8\""), 3);
    /* without intervals every cell is coloured but the one at 1 exactly (no side) */
    assert_int_equal(svg_heatmap(path, "t", rows, 1, cols, 5, v, NULL, NULL, NULL), 0);
    assert_int_equal(count(path, "fill=\"#e8e8e8\""), 1);
}

static void a_gap_breaks_the_line_and_swatches_are_their_series(void **state)
{
    (void)state;
    char path[300];
    snprintf(path, sizeof(path), "%s/p.svg", g_dir);
    const double line[5][2] = {{0, 0}, {1, 0}, {NAN, NAN}, {2, 1}, {3, 1}};
    const double dots[2][2] = {{0, 1}, {1, 1}};
    const svg_layer_t L[3] = {{&line[0][0], 5, 2, SVG_LINE, "#111111", "path"},
                              {&dots[0][0], 2, 2, SVG_DOTS, "#222222", "points"},
                              {&dots[0][0], 2, 2, SVG_CROSS, "#333333", "crosses"}};
    assert_int_equal(svg_plot(path, "t", L, 3), 0);
    assert_int_equal(count(path, "<polyline fill=\"none\" stroke=\"#111111\""), 2);
    assert_int_equal(count(path, "stroke=\"#111111\" stroke-width=\"2\""), 1);      /* the path's swatch */
    assert_int_equal(count(path, "stroke=\"#222222\"/>"), 3);                     /* two dots + the swatch */
    assert_int_equal(count(path, "l6 6m0 -6l-6 6\" stroke=\"#333333\""), 3);     /* two crosses + the swatch */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_cell_whose_interval_holds_1_is_grey),
        cmocka_unit_test(a_gap_breaks_the_line_and_swatches_are_their_series),
    };
    return cmocka_run_group_tests(tests, tmpdir_setup, tmpdir_teardown);
}
