/* libFuzzer: the text parsers of the tools on any bytes - the drive log (log.txt), the 6-DoF log
 * and the configuration files of data/ (one input is written as all three). Invariants: no crash, hang or
 * sanitizer report; a refusal names FILE:LINE; what is accepted is in range. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "conf.h"
#include "log.h"
#include "log3.h"

static char g_dir[64];

/* the scratch folder goes when the run ends */
static void remove_dir(void)
{
    char cmd[128];
    snprintf(cmd, sizeof(cmd), "rm -rf %s", g_dir);
    if (system(cmd) != 0) fprintf(stderr, "fuzz_text: cannot remove %s\n", g_dir);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (g_dir[0] == '\0') {
        snprintf(g_dir, sizeof(g_dir), "/tmp/lslam-fuzz-text-%d", (int)getpid());
        char cmd[128];
        snprintf(cmd, sizeof(cmd), "mkdir -p %s", g_dir);
        if (system(cmd) != 0) abort();
        atexit(remove_dir);
    }
    char path[128];
    snprintf(path, sizeof(path), "%s/log.txt", g_dir);
    FILE *fp = fopen(path, "wb");
    if (fp == NULL) abort();
    fwrite(data, 1, size, fp);
    fclose(fp);
    /* the drive log */
    drive_log_t g;
    char err[512];
    if (log_read_dir(&g, g_dir, err, sizeof(err)) == 0) {
        for (size_t i = 0; i < g.n_ev; i++) {
            if (i > 0 && g.ev[i].t_us < g.ev[i - 1].t_us) abort(); /* promised non-decreasing */
            if (g.ev[i].kind == 'C' && !(isfinite(g.ev[i].v_mps) && isfinite(g.ev[i].u1))) abort();
        }
        if (g.meta.vehicle.motion != LSLAM_MOTION_CAR && g.meta.vehicle.motion != LSLAM_MOTION_RATE) abort();
        for (size_t k = 0; k < g.n_obs; k++)
            if (!isfinite(g.obs[k].range_m) || !isfinite(g.obs[k].bearing_rad)) abort();
        log_free(&g);
    } else if (strstr(err, "log.txt") == NULL) {
        abort(); /* a refusal names the file */
    }
    /* the same bytes as a 6-DoF log (read whatever its first line; no truth files here) */
    drive3_t d3;
    log3_meta_t m3;
    if (log3_read_dir(&d3, &m3, g_dir, err, sizeof(err)) == 0) {
        if (d3.n == 0 || d3.has_truth) abort();
        for (size_t k = 0; k < d3.n; k++) {
            if (k > 0 && !(d3.t_us[k] > d3.t_us[k - 1])) abort(); /* promised increasing */
            if (d3.count[k] > LSLAM3_MAX_OBS || d3.first[k] + d3.count[k] > d3.n_obs) abort();
            for (int i = 0; i < 6; i++)
                if (!isfinite(d3.u[k][i])) abort();
        }
        drive3_free(&d3);
    } else if (strstr(err, "log.txt") == NULL) {
        abort(); /* a refusal names the file */
    }
    /* the same bytes as a configuration file */
    conf_t c;
    if (conf_read(&c, path, err, sizeof(err)) == 0) {
        double d;
        unsigned u;
        const char *s;
        for (size_t i = 0; i < c.n; i++) {
            const int r = conf_f64(&c, c.it[i].key, -1e6, 1e6, &d, err, sizeof(err));
            if (r == 0 && !(d >= -1e6 && d <= 1e6)) abort();
            if (r < 0 && strstr(err, "log.txt:") == NULL) abort();
            (void)conf_uint(&c, c.it[i].key, 0, 100, &u, err, sizeof(err));
            (void)conf_str(&c, c.it[i].key, &s);
        }
        if (conf_check_unused(&c, err, sizeof(err)) != 0) abort(); /* every key was looked up */
        conf_free(&c);
    } else if (strstr(err, "log.txt") == NULL) {
        abort();
    }
    return 0;
}
