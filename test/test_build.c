/* A program compiled with other capacities than the library it links (here 10 particles against
 * the library's default) is refused by every init call with LSLAM_ERR_BUILD, and the library does
 * not touch its state (its structs have another size and layout: writing them would overrun
 * them). Linked against the default build of the core (test/test.mk compiles this file with
 * -DLSLAM_MAX_PARTICLES=10). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "lslam/filter3.h"
#include "lslam/lslam.h"
#include "lslam/runner.h"

#if LSLAM_MAX_PARTICLES != 10
#error "test_build is compiled with -DLSLAM_MAX_PARTICLES=10 (test/test.mk)"
#endif

/* the bytes of a state the library must leave alone */
static int untouched(const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; i++) {
        if (b[i] != 0xA5u) return 0;
    }
    return 1;
}

static lslam_filter_t g_f;
static lslam3_filter_t g_f3;
static lslam_runner_t g_r;

static void another_build_is_refused_and_its_state_untouched(void **state)
{
    (void)state;
    /* the library's key is not this program's */
    assert_true(lslam_build_key() != LSLAM_BUILD_KEY);
    memset(&g_f, 0xA5, sizeof(g_f));
    lslam_params_t prm;
    lslam_params_default(&prm, LSLAM_FILTER_LSLAM);
    prm.n_particles = 4;
    const lslam_pose_t start = {0.0f, 0.0f, 0.0f};
    assert_int_equal(lslam_init(&g_f, &prm, &start, 1u), LSLAM_ERR_BUILD);
    assert_true(untouched(&g_f, sizeof(g_f)));
    assert_string_equal(lslam_status_str(LSLAM_ERR_BUILD),
                        "compiled with other capacities than the library (config.h)");

    memset(&g_f3, 0xA5, sizeof(g_f3));
    lslam3_params_t p3;
    lslam3_params_default(&p3);
    p3.n_particles = 4;
    const float p0[3] = {0.0f, 0.0f, 0.0f};
    const float R0[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    assert_int_equal(lslam3_init(&g_f3, &p3, p0, R0, 1u), LSLAM_ERR_BUILD);
    assert_true(untouched(&g_f3, sizeof(g_f3)));

    memset(&g_r, 0xA5, sizeof(g_r));
    assert_int_equal(lslam_runner_init(&g_r, &g_f, 50000), LSLAM_ERR_BUILD);
    assert_true(untouched(&g_r, sizeof(g_r)));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(another_build_is_refused_and_its_state_untouched),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
