/* Maps on disk (tools/mapfile.h). */
#include "mapfile.h"

#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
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
static int write_atomic(const char *path, const uint8_t *b, size_t len, char *err, size_t errlen)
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
    const int rc = write_atomic(path, b, len, err, errlen);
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

static const cli_opt_t k_map_opts[] = {
    {"json", 0, "show: the map as a JSON object: its header and every landmark"},
    {"sigma-m", 1, "import: the standard deviation of lines that give a position only (default 0.05 m)"},
};

/* lslam map import TXT OUT: a planar map from text - each line "x y" (ids 0, 1, ... in order; a
 * covariance sigma^2 I) or "id x y Pxx Pxy Pyy confirmed" (what show writes); '#' comments */
static int map_import(const char *txt, const char *out, double sigma)
{
    FILE *fp = fopen(txt, "r");
    if (fp == NULL) {
        fprintf(stderr, "lslam map: cannot read %s: %s\n", txt, strerror(errno));
        return 1;
    }
    static lslam_map_landmark_t lm[LSLAM_MAX_LANDMARKS];
    uint16_t n = 0;
    char line[512];
    unsigned no = 0;
    int rc = 0;
    while (rc == 0 && fgets(line, sizeof(line), fp) != NULL) {
        no++;
        char *h = strchr(line, '#');
        if (h != NULL) *h = '\0';
        double a[7];
        char tail[2];
        const int k = sscanf(line, "%lf %lf %lf %lf %lf %lf %lf %1s", &a[0], &a[1], &a[2], &a[3], &a[4], &a[5], &a[6],
                             tail);
        if (k <= 0) continue; /* blank */
        if ((k != 2 && k != 7) || n == LSLAM_MAX_LANDMARKS) {
            fprintf(stderr, "lslam map: %s:%u: %s\n", txt, no,
                    n == LSLAM_MAX_LANDMARKS ? "more landmarks than this build holds"
                                             : "expected 'x y' or 'id x y Pxx Pxy Pyy confirmed'");
            rc = 1;
            break;
        }
        memset(&lm[n], 0, sizeof(lm[n]));
        if (k == 2) {
            lm[n].id = n;
            lm[n].m[0] = (float)a[0];
            lm[n].m[1] = (float)a[1];
            lm[n].P[0] = lm[n].P[2] = (float)(sigma * sigma);
            lm[n].confirmed = 1u;
        } else {
            if (a[0] < 0 || a[0] != (double)(uint32_t)a[0] || (a[6] != 0 && a[6] != 1)) {
                fprintf(stderr, "lslam map: %s:%u: an id is a whole number, confirmed 0 or 1\n", txt, no);
                rc = 1;
                break;
            }
            lm[n].id = (uint32_t)a[0];
            for (int c = 0; c < 2; c++) lm[n].m[c] = (float)a[1 + c];
            for (int q = 0; q < 3; q++) lm[n].P[q] = (float)a[3 + q];
            lm[n].confirmed = (uint8_t)a[6];
        }
        n++;
    }
    fclose(fp);
    if (rc != 0) return rc;
    if (n == 0u) {
        fprintf(stderr, "lslam map: %s: no landmark in it\n", txt);
        return 1;
    }
    static uint8_t b[LSLAM_MAP_HEADER_BYTES + LSLAM_MAP_RECORD2_BYTES * LSLAM_MAX_LANDMARKS];
    size_t len = 0;
    lslam_map_error_t why = LSLAM_MAP_OK;
    if (lslam_map_encode(2, lm, n, b, sizeof(b), &len) != LSLAM_OK || lslam_map_check(b, len, NULL, &why) != LSLAM_OK) {
        fprintf(stderr, "lslam map: %s: not a map: %s\n", txt, lslam_map_error_str(why));
        return 1;
    }
    char err[1200];
    if (write_atomic(out, b, len, err, sizeof(err)) != 0) {
        fprintf(stderr, "lslam map: %s\n", err);
        return 1;
    }
    printf("wrote %s: %u planar landmarks, %zu bytes\n", out, (unsigned)n, len);
    return 0;
}

int cmd_map(int argc, char **argv)
{
    const size_t N = sizeof(k_map_opts) / sizeof(k_map_opts[0]);
    cli_vals_t v;
    const int rc = cli_parse(argc, argv, "map", "show FILE [--json] | import TXT OUT [--sigma-m S]", k_map_opts, N, &v);
    if (rc != 0) return rc > 0 ? 0 : 2;
    if (v.n_pos == 3 && strcmp(v.pos[0], "import") == 0) {
        double sigma = 0.05;
        const char *s = cli_get(&v, k_map_opts, N, "sigma-m");
        if (s != NULL && cli_f64("map", "sigma-m", s, 1e-6, 1e3, &sigma) != 0) return 2;
        return map_import(v.pos[1], v.pos[2], sigma);
    }
    if (v.n_pos != 2 || strcmp(v.pos[0], "show") != 0) {
        fprintf(stderr, "lslam map: usage: lslam map show FILE [--json] | lslam map import TXT OUT [--sigma-m S]\n");
        return 2;
    }
    const char *path = v.pos[1];
    uint8_t *b = NULL;
    size_t len = 0;
    char err[700];
    if (map_file_read(path, &b, &len, err, sizeof(err)) != 0) {
        fprintf(stderr, "lslam map: %s\n", err);
        return 1;
    }
    lslam_map_info_t info;
    (void)lslam_map_check(b, len, &info, NULL);
    unsigned tentative = 0;
    for (uint16_t i = 0; i < info.count; i++) {
        lslam_map_landmark_t lm;
        (void)lslam_map_landmark(b, len, i, &lm);
        tentative += lm.confirmed == 0u;
    }
    const int json = cli_has(&v, k_map_opts, N, "json");
    const int ours = info.build_key == (uint32_t)LSLAM_BUILD_KEY;
    if (json) {
        printf("{\"file\": \"%s\", \"dimension\": %u, \"landmarks\": %u, \"tentative\": %u, \"bytes\": %zu, "
               "\"writer_capacity\": %u, \"writer_build_key\": \"0x%08" PRIx32 "\", \"this_build\": %s, \"map\": [",
               path, (unsigned)info.dim, (unsigned)info.count, tentative, len, (unsigned)info.capacity,
               info.build_key, ours ? "true" : "false");
    } else {
        printf("map %s: %s, %u landmarks (%u tentative), %zu bytes; written by a build holding %u landmarks "
               "(build key 0x%08" PRIx32 "%s)\n", path, info.dim == 2u ? "planar" : "6-DoF", (unsigned)info.count,
               tentative, len, (unsigned)info.capacity, info.build_key, ours ? ", this build's" : ", another build's");
        printf(info.dim == 2u ? "# id x y Pxx Pxy Pyy confirmed\n" : "# id x y z Pxx Pxy Pxz Pyy Pyz Pzz\n");
    }
    for (uint16_t i = 0; i < info.count; i++) {
        lslam_map_landmark_t lm;
        (void)lslam_map_landmark(b, len, i, &lm);
        const int nm = info.dim == 2u ? 2 : 3, np = info.dim == 2u ? 3 : 6;
        if (json) {
            printf("%s{\"id\": %" PRIu32 ", \"m\": [", i ? ", " : "", lm.id);
            for (int c = 0; c < nm; c++) printf("%s%.9g", c ? ", " : "", (double)lm.m[c]);
            printf("], \"P\": [");
            for (int q = 0; q < np; q++) printf("%s%.9g", q ? ", " : "", (double)lm.P[q]);
            printf("], \"confirmed\": %s}", lm.confirmed ? "true" : "false");
        } else {
            printf("%" PRIu32, lm.id);
            for (int c = 0; c < nm; c++) printf(" %.9g", (double)lm.m[c]);
            for (int q = 0; q < np; q++) printf(" %.9g", (double)lm.P[q]);
            if (info.dim == 2u) printf(" %u", (unsigned)lm.confirmed);
            printf("\n");
        }
    }
    if (json) printf("]}\n");
    free(b);
    return 0;
}
