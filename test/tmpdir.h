/* A scratch directory for the tests that write files: created by tmpdir_setup (a CMocka group
 * setup), removed with everything in it by tmpdir_teardown. */
#ifndef LSLAM_TEST_TMPDIR_H
#define LSLAM_TEST_TMPDIR_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include <cmocka.h>

static char g_dir[256];

static inline int tmpdir_setup(void **state)
{
    (void)state;
    snprintf(g_dir, sizeof(g_dir), "/tmp/lslam-test-XXXXXX");
    return mkdtemp(g_dir) == NULL;
}

static inline int tmpdir_teardown(void **state)
{
    (void)state;
    char cmd[300];
    snprintf(cmd, sizeof(cmd), "rm -rf %s", g_dir);
    return system(cmd);
}

/* dir/name with the text (the test fails where it cannot be written) */
static inline void tmpdir_write(const char *dir, const char *name, const char *text)
{
    char p[600];
    snprintf(p, sizeof(p), "%s/%s", dir, name);
    FILE *fp = fopen(p, "w");
    assert_non_null(fp);
    assert_true(fputs(text, fp) >= 0);
    assert_int_equal(fclose(fp), 0);
}

/* dir/name with n bytes of data (binary) */
static inline void tmpdir_write_n(const char *dir, const char *name, const void *data, size_t n)
{
    char p[600];
    snprintf(p, sizeof(p), "%s/%s", dir, name);
    FILE *fp = fopen(p, "wb");
    assert_non_null(fp);
    assert_int_equal(fwrite(data, 1, n, fp), n);
    assert_int_equal(fclose(fp), 0);
}

#endif
