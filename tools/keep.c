/* A filter's state on disk (tools/keep.h). */
#include "keep.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "lslam/checkpoint.h"
#include "lslam/mapio.h"

int file_read_all(const char *path, uint8_t **buf, size_t *len, char *err, size_t errlen)
{
    *buf = NULL;
    *len = 0;
    FILE *fp = fopen(path, "rb");
    if (fp == NULL) {
        snprintf(err, errlen, "cannot read %s: %s", path, strerror(errno));
        return -1;
    }
    size_t cap = 4096, n = 0;
    uint8_t *b = malloc(cap);
    while (b != NULL) {
        n += fread(b + n, 1, cap - n, fp);
        if (n < cap) break;
        uint8_t *nb = cap < ((size_t)1 << 30) ? realloc(b, 2 * cap) : NULL;
        if (nb == NULL) {
            free(b);
            b = NULL;
            break;
        }
        b = nb;
        cap *= 2;
    }
    const int bad = ferror(fp);
    fclose(fp);
    if (b == NULL || bad) {
        free(b);
        snprintf(err, errlen, "cannot read %s: %s", path, b == NULL ? "too large or out of memory" : "read error");
        return -1;
    }
    *buf = b;
    *len = n;
    return 0;
}

int map_file_read(const char *path, uint8_t **buf, size_t *len, char *err, size_t errlen)
{
    uint8_t *b = NULL;
    size_t n = 0;
    if (file_read_all(path, &b, &n, err, errlen) != 0) return -1;
    lslam_map_error_t why = LSLAM_MAP_OK;
    if (lslam_map_check(b, n, NULL, &why) != LSLAM_OK) {
        snprintf(err, errlen, "%s: not a map this build reads: %s", path, lslam_map_error_str(why));
        free(b);
        return -1;
    }
    *buf = b;
    *len = n;
    return 0;
}

/* the bytes to path.tmp, then renamed over path: a reader never sees half a map */
int file_write_atomic(const char *path, const uint8_t *b, size_t len, char *err, size_t errlen)
{
    char tmp[1100];
    snprintf(tmp, sizeof(tmp), "%s.tmp", path);
    FILE *fp = fopen(tmp, "wb");
    const int ok = fp != NULL && fwrite(b, 1, len, fp) == len;
    const int closed = fp != NULL && fclose(fp) == 0;
    if (!ok || !closed || rename(tmp, path) != 0) {
        snprintf(err, errlen, "cannot write %s: %s", path, strerror(errno));
        (void)remove(tmp);
        return -1;
    }
    return 0;
}

/* a particle's map encoded by the dimension's writer into a buffer of its capacity, then to path */
typedef lslam_status_t (*map_writer_fn)(const void *f, uint16_t particle, uint8_t *buf, size_t cap, size_t *len);

static lslam_status_t write2(const void *f, uint16_t particle, uint8_t *buf, size_t cap, size_t *len)
{
    return lslam_map_write((const lslam_filter_t *)f, particle, buf, cap, len);
}

static lslam_status_t write3(const void *f, uint16_t particle, uint8_t *buf, size_t cap, size_t *len)
{
    return lslam3_map_write((const lslam3_filter_t *)f, particle, buf, cap, len);
}

static int write_map_file(const void *f, map_writer_fn w, size_t cap, uint16_t particle, const char *path, char *err,
                          size_t errlen)
{
    uint8_t *b = malloc(cap);
    size_t len = 0;
    if (b == NULL || w(f, particle, b, cap, &len) != LSLAM_OK) {
        free(b);
        snprintf(err, errlen, "cannot encode the map of particle %u", (unsigned)particle);
        return -1;
    }
    const int rc = file_write_atomic(path, b, len, err, errlen);
    free(b);
    return rc;
}

int map_file_write(const lslam_filter_t *f, uint16_t particle, const char *path, char *err, size_t errlen)
{
    return write_map_file(f, write2, lslam_map_bytes(2, LSLAM_MAX_LANDMARKS), particle, path, err, errlen);
}

int map_file_write3(const lslam3_filter_t *f, uint16_t particle, const char *path, char *err, size_t errlen)
{
    return write_map_file(f, write3, lslam_map_bytes(3, LSLAM3_MAX_LANDMARKS), particle, path, err, errlen);
}

int run_checkpoint_write(const char *path, const lslam_filter_t *f, const lslam3_filter_t *f3, uint64_t next,
                         char *err, size_t errlen)
{
    const size_t len = RUN_CKPT_HEAD + (f != NULL ? lslam_checkpoint_bytes(f) : lslam3_checkpoint_bytes(f3));
    uint8_t *b = malloc(len);
    size_t got = 0;
    const lslam_status_t st = b == NULL ? LSLAM_ERR_CAPACITY
                              : f != NULL ? lslam_checkpoint_write(f, b + RUN_CKPT_HEAD, len - RUN_CKPT_HEAD, &got)
                                          : lslam3_checkpoint_write(f3, b + RUN_CKPT_HEAD, len - RUN_CKPT_HEAD, &got);
    if (st != LSLAM_OK) {
        free(b);
        snprintf(err, errlen, "cannot write the filter's checkpoint: %s", lslam_status_str(st));
        return -1;
    }
    memcpy(b, "LSRN", 4);
    for (int i = 0; i < 4; i++) b[4 + i] = (uint8_t)(i == 0 ? 1u : 0u);
    for (int i = 0; i < 8; i++) b[8 + i] = (uint8_t)(next >> (8 * i));
    const int rc = file_write_atomic(path, b, len, err, errlen);
    free(b);
    return rc;
}

int run_checkpoint_check(const uint8_t *b, size_t len, uint64_t *next, char *err, size_t errlen)
{
    if (len < RUN_CKPT_HEAD || memcmp(b, "LSRN", 4) != 0 || b[4] != 1u || b[5] != 0u || b[6] != 0u || b[7] != 0u) {
        snprintf(err, errlen, "not a run's checkpoint (written by lslam run --checkpoint-every)");
        return -1;
    }
    uint64_t e = 0;
    for (int i = 0; i < 8; i++) e |= (uint64_t)b[8 + i] << (8 * i);
    *next = e;
    return 0;
}

void keep_opts_free(keep_opts_t *o)
{
    free(o->map);
    free(o->resume);
    memset(o, 0, sizeof(*o));
}

int keep_opts_parse(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, keep_opts_t *o)
{
    memset(o, 0, sizeof(*o));
    o->spread_turn_rad = 3.14159265358979;
    const char *map = cli_get(v, spec, n, "map");
    const char *rs = cli_get(v, spec, n, "resume");
    const char *sp = cli_get(v, spec, n, "spread");
    const char *sh = cli_get(v, spec, n, "spread-heading");
    const char *ce = cli_get(v, spec, n, "checkpoint-every");
    o->checkpoint = cli_get(v, spec, n, "checkpoint");
    o->save_map = cli_get(v, spec, n, "save-map");
    o->localise = (uint8_t)cli_has(v, spec, n, "localise");
    int resumes = 0; /* run takes --resume, replay does not */
    for (size_t i = 0; i < n; i++) resumes |= strcmp(spec[i].name, "resume") == 0;
    if (o->localise && map == NULL && rs == NULL) {
        fprintf(stderr, "lslam %s: --localise needs --map F%s (the map to localise on)\n", cmd,
                resumes ? " or --resume F" : "");
        return 2;
    }
    if (rs != NULL && (map != NULL || sp != NULL)) {
        fprintf(stderr, "lslam %s: --resume takes the filter as it was: no --map or --spread\n", cmd);
        return 2;
    }
    if (sp != NULL && cli_f64(cmd, "spread", sp, 0.0, 1e5, &o->spread_m) != 0) return 2;
    if (sh != NULL && sp == NULL) {
        fprintf(stderr, "lslam %s: --spread-heading goes with --spread S\n", cmd);
        return 2;
    }
    const char *so = cli_get(v, spec, n, "spread-off");
    if (so != NULL && sp == NULL) {
        fprintf(stderr, "lslam %s: --spread-off goes with --spread S\n", cmd);
        return 2;
    }
    size_t k = 0;
    if (so != NULL && (cli_f64_list(cmd, "spread-off", so, -1e6, 1e6, o->spread_off, 3, &k) != 0 || k < 2)) {
        fprintf(stderr, "lslam %s: --spread-off: give 'DX,DY' or 'DX,DY,DZ' [m]\n", cmd);
        return 2;
    }
    double deg = 180.0;
    if (sh != NULL && cli_f64(cmd, "spread-heading", sh, 0.0, 180.0, &deg) != 0) return 2;
    o->spread_turn_rad = deg * 3.14159265358979 / 180.0;
    uint64_t every = 0;
    if (ce != NULL && cli_u64(cmd, "checkpoint-every", ce, 1, 1000000000, &every) != 0) return 2;
    o->checkpoint_every = (unsigned)every;
    if ((every != 0) != (o->checkpoint != NULL)) {
        fprintf(stderr, "lslam %s: --checkpoint-every N and --checkpoint F go together\n", cmd);
        return 2;
    }
    char err[800];
    if (map != NULL && map_file_read(map, &o->map, &o->map_len, err, sizeof(err)) != 0) {
        fprintf(stderr, "lslam %s: --map: %s\n", cmd, err);
        return 1;
    }
    if (rs != NULL) {
        /* a run's checkpoint is checked here; a replay's (another layout) by the replay */
        if (file_read_all(rs, &o->resume, &o->resume_len, err, sizeof(err)) != 0 ||
            (strcmp(cmd, "replay") != 0 && run_checkpoint_check(o->resume, o->resume_len, &o->resume_next, err, sizeof(err)) != 0)) {
            fprintf(stderr, "lslam %s: --resume: %s%s%s\n", cmd, o->resume != NULL ? rs : "", o->resume != NULL ? ": " : "",
                    err);
            keep_opts_free(o);
            return 1;
        }
    }
    return 0;
}

