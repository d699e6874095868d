/* A scratch directory for the tests that write files: created by tmpdir_setup (a CMocka group
 * setup), removed with everything in it by tmpdir_teardown. */
#ifndef LSLAM_TEST_TMPDIR_H
#define LSLAM_TEST_TMPDIR_H

#include <stdio.h>
#include <stdlib.h>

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

#endif
