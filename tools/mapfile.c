/* Maps on disk (tools/mapfile.h): lslam map show|import|lcm, and a map as an LCM map_t. */
#include "mapfile.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <lcm/eventlog.h>

#include "cli.h"
#include "lcm/lcm_msgs.h"
#include "lslam/mapio.h"
#include "lslam_msg_map_t.h"
#include "replay.h"
#include "svg.h"

static const cli_opt_t k_map_opts[] = {
    {"json", 0, "show: the map as a JSON object: its header and every landmark"},
    {"plot", 1, "show: a picture of the map (SVG, top view): each landmark and its 2-sigma ellipse"},
    {"sigma-m", 1, "import: the standard deviation of lines that give a position only (default 0.05 m)"},
    {"channel", 1, "lcm, import of an LCM log: the map_t channel (default LSLAM_MAP, what live publishes)"},
    {"dof", 1, "import of an LCM log: 2 (a planar map, default) or 6 (map_t does not say)"},
};

#define MAP_ROWS_MAX MAP_MSG_ROWS

void map_rows_of(const uint8_t *map, size_t len, map_rows_t *out)
{
    lslam_map_info_t info;
    memset(&info, 0, sizeof(info));
    (void)lslam_map_check(map, len, &info, NULL);
    out->n = 0;
    for (uint16_t i = 0; i < info.count && i < MAP_MSG_ROWS; i++) {
        lslam_map_landmark_t lm;
        if (lslam_map_landmark(map, len, i, &lm) != LSLAM_OK) break;
        out->id[i] = lm.id == LSLAM_ID_UNKNOWN ? -1 : (int64_t)lm.id;
        for (int c = 0; c < 3; c++) out->pos[i][c] = c < (int)info.dim ? lm.m[c] : 0.0f;
        const float c2[6] = {lm.P[0], lm.P[1], 0.0f, lm.P[2], 0.0f, 0.0f}; /* {xx xy xz yy yz zz} */
        for (int q = 0; q < 6; q++) out->cov[i][q] = info.dim == 2u ? c2[q] : lm.P[q];
        out->confirmed[i] = (int8_t)lm.confirmed;
        out->sightings[i] = lm.hits;
        out->pos_rows[i] = out->pos[i];
        out->cov_rows[i] = out->cov[i];
        out->n = (int32_t)i + 1;
    }
}

int map_rows_encode(map_rows_t *rows, int64_t utime, void *buf, int cap)
{
    lslam_msg_map_t m = {utime, rows->n, rows->id, rows->pos_rows, rows->cov_rows, rows->confirmed, rows->sightings};
    const int need = lslam_msg_map_t_encoded_size(&m);
    if (need > cap) return -1;
    return lslam_msg_map_t_encode(buf, 0, cap, &m) == need ? need : -1;
}

/* show --plot: the landmarks (confirmed and tentative apart) and each one's 2-sigma ellipse of its
 * x-y covariance, 24 points a ring, rings apart (a point that is not finite breaks a line) */
static int map_plot(const char *file, const char *path, const uint8_t *b, size_t len, const lslam_map_info_t *info)
{
    enum { RING = 25 };
    double (*conf)[2] = calloc((size_t)info->count + 1u, sizeof(*conf));
    double (*tent)[2] = calloc((size_t)info->count + 1u, sizeof(*tent));
    double (*ell)[2] = calloc(((size_t)info->count + 1u) * (RING + 1u), sizeof(*ell));
    if (conf == NULL || tent == NULL || ell == NULL) {
        free(conf);
        free(tent);
        free(ell);
        fprintf(stderr, "lslam map: out of memory\n");
        return 1;
    }
    size_t nc = 0, nt = 0, ne = 0;
    for (uint16_t i = 0; i < info->count; i++) {
        lslam_map_landmark_t lm;
        (void)lslam_map_landmark(b, len, i, &lm);
        double(*dst)[2] = lm.confirmed ? &conf[nc++] : &tent[nt++];
        (*dst)[0] = lm.m[0];
        (*dst)[1] = lm.m[1];
        /* the x-y block {xx, xy, yy}: planar P[0..2], 6-DoF P[0], P[1], P[3] */
        const double a = lm.P[0], c = lm.P[1], d = info->dim == 2u ? lm.P[2] : lm.P[3];
        const double tr = 0.5 * (a + d), det = sqrt(0.25 * (a - d) * (a - d) + c * c);
        const double l1 = tr + det, l2 = tr - det > 0.0 ? tr - det : 0.0;
        const double th = 0.5 * atan2(2.0 * c, a - d);
        for (int k = 0; k < RING; k++) {
            const double t = 6.283185307179586 * k / (RING - 1);
            const double u = 2.0 * sqrt(l1) * cos(t), w = 2.0 * sqrt(l2) * sin(t);
            ell[ne][0] = lm.m[0] + cos(th) * u - sin(th) * w;
            ell[ne][1] = lm.m[1] + sin(th) * u + cos(th) * w;
            ne++;
        }
        ell[ne][0] = ell[ne][1] = NAN;
        ne++;
    }
    const svg_layer_t layers[3] = {
        {&ell[0][0], ne, 2, SVG_LINE, "#9ab", "2-sigma ellipses"},
        {&conf[0][0], nc, 2, SVG_CROSS, "#c33", "landmarks"},
        {&tent[0][0], nt, 2, SVG_DOTS, "#888", "tentative landmarks"},
    };
    char title[700];
    snprintf(title, sizeof(title), "map %s: %u %s landmarks%s", path, (unsigned)info->count,
             info->dim == 2u ? "planar" : "6-DoF (top view)", nt ? ", tentative ones grey" : "");
    const int rc = svg_plot_axes(file, title, "x [m]", "y [m]", layers, nt ? 3u : 2u) == 0 ? 0 : 1;
    if (rc != 0) fprintf(stderr, "lslam map: cannot write %s\n", file);
    free(conf);
    free(tent);
    free(ell);
    return rc;
}

/* lslam map lcm FILE OUT.lcmlog: the map as one map_t event of an LCM log on channel */
static int map_lcm(const char *path, const char *out, const char *channel)
{
    uint8_t *b = NULL;
    size_t len = 0;
    char err[700];
    if (map_file_read(path, &b, &len, err, sizeof(err)) != 0) {
        fprintf(stderr, "lslam map: %s\n", err);
        return 1;
    }
    static map_rows_t rows;
    map_rows_of(b, len, &rows);
    free(b);
    const int cap = 64 + rows.n * (8 + 12 + 24 + 1 + 4);
    void *buf = malloc((size_t)cap);
    const int mlen = buf != NULL ? map_rows_encode(&rows, 0, buf, cap) : -1;
    lcm_eventlog_t *log = lcm_eventlog_create(out, "w");
    int rc = mlen < 0 || log == NULL;
    if (rc == 0) {
        lcm_eventlog_event_t ev;
        memset(&ev, 0, sizeof(ev));
        ev.timestamp = 0;
        ev.channellen = (int32_t)strlen(channel);
        ev.channel = (char *)(uintptr_t)channel;
        ev.datalen = mlen;
        ev.data = buf;
        rc = lcm_eventlog_write_event(log, &ev) != 0;
    }
    if (log != NULL) lcm_eventlog_destroy(log);
    free(buf);
    if (rc != 0) {
        fprintf(stderr, "lslam map: cannot write %s\n", out);
        return 1;
    }
    printf("wrote %s: the map of %s (%d landmarks) as one map_t on %s\n", out, path, (int)rows.n, channel);
    return 0;
}

/* 1 when path begins as an LCM event log does (its sync word) */
static int is_lcm_log(const char *path)
{
    FILE *fp = fopen(path, "rb");
    unsigned char w[4] = {0, 0, 0, 0};
    const int ok = fp != NULL && fread(w, 1, 4, fp) == 4;
    if (fp != NULL) fclose(fp);
    return ok && w[0] == 0xEDu && w[1] == 0xA1u && w[2] == 0xDAu && w[3] == 0x01u;
}

/* lslam map import IN.lcmlog OUT: the last map_t on channel of an LCM log as a map file */
static int map_import_lcm(const char *in, const char *out, const char *channel, uint8_t dim)
{
    lcm_eventlog_t *log = lcm_eventlog_create(in, "r");
    if (log == NULL) {
        fprintf(stderr, "lslam map: cannot read %s: %s\n", in, strerror(errno));
        return 1;
    }
    static lslam_map_landmark_t rows[MAP_ROWS_MAX];
    const uint16_t cap = (uint16_t)(dim == 3u ? LSLAM3_MAX_LANDMARKS : LSLAM_MAX_LANDMARKS);
    static uint8_t b[LSLAM_MAP_HEADER_BYTES + LSLAM_MAP_RECORD3_BYTES * MAP_ROWS_MAX];
    size_t len = 0;
    unsigned maps = 0, bad = 0;
    struct stat sb;
    lcm_in_t li = {log, in, stat(in, &sb) == 0 ? (long)sb.st_size : 0, 0, 0};
    char cut[900] = "";
    lcm_eventlog_event_t *ev;
    int nx;
    while ((nx = replay_lcm_next(&li, &ev, cut, sizeof(cut))) == 1) {
        if (strcmp(ev->channel, channel) == 0) {
            uint16_t n = 0;
            int64_t t = 0;
            const lslam_lcm_result_t r = lslam_lcm_decode_map(ev->data, (size_t)ev->datalen, dim, rows, cap, &n, &t);
            if (r == LSLAM_LCM_OK && lslam_map_encode(dim, rows, n, b, sizeof(b), &len) == LSLAM_OK) {
                maps++;
            } else if (bad++ < 3) {
                fprintf(stderr, "lslam map: %s: event %" PRId64 " on %s: %s\n", in, ev->eventnum, channel,
                        r != LSLAM_LCM_OK ? lslam_lcm_str(r) : "more landmarks than this build holds");
            }
        }
        lcm_eventlog_free_event(ev);
    }
    lcm_eventlog_destroy(log);
    if (nx < 0) { /* a log cut short or damaged: its last map may be the one lost */
        fprintf(stderr, "lslam map: %s\n", cut);
        return 1;
    }
    lslam_map_error_t why = LSLAM_MAP_OK;
    if (maps == 0u || bad > 0u) {
        fprintf(stderr, "lslam map: %s: %u map_t on %s that decode, %u that do not\n", in, maps, channel, bad);
        return 1;
    }
    if (lslam_map_check(b, len, NULL, &why) != LSLAM_OK) {
        fprintf(stderr, "lslam map: %s: its last map_t is not a map: %s\n", in, lslam_map_error_str(why));
        return 1;
    }
    char err[1200];
    if (file_write_atomic(out, b, len, err, sizeof(err)) != 0) {
        fprintf(stderr, "lslam map: %s\n", err);
        return 1;
    }
    printf("wrote %s: the last of %u map_t on %s, %s, %zu bytes\n", out, maps, channel, dim == 3u ? "6-DoF" : "planar",
           len);
    return 0;
}

/* lslam map import TXT OUT: a map from text, one landmark a line ('#' comments): a planar one of
 * "x y" (a survey: ids 0, 1, ... in order, covariance sigma^2 I, never seen) or "id x y Pxx Pxy
 * Pyy confirmed sightings" (what show writes; without sightings: 1), a 6-DoF one of "x y z" or "id
 * x y z Pxx Pxy Pxz Pyy Pyz Pzz sightings"; every line of one dimension */
static int map_import(const char *txt, const char *out, double sigma)
{
    FILE *fp = fopen(txt, "r");
    if (fp == NULL) {
        fprintf(stderr, "lslam map: cannot read %s: %s\n", txt, strerror(errno));
        return 1;
    }
    static lslam_map_landmark_t lm[MAP_ROWS_MAX];
    uint16_t n = 0;
    uint8_t dim = 0;
    char line[768];
    unsigned no = 0;
    int rc = 0;
    while (rc == 0 && fgets(line, sizeof(line), fp) != NULL) {
        no++;
        char *h = strchr(line, '#');
        if (h != NULL) *h = '\0';
        double a[11];
        char tail[2];
        const int k = sscanf(line, "%lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %1s", &a[0], &a[1], &a[2], &a[3],
                             &a[4], &a[5], &a[6], &a[7], &a[8], &a[9], &a[10], tail);
        if (k <= 0 && line[strspn(line, " \t\r\n")] == '\0') continue; /* blank */
        /* anything else that is not numbers - words, a binary file's bytes - is refused below */
        const uint8_t d = k == 2 || k == 7 || k == 8 ? 2u : k == 3 || k == 10 || k == 11 ? 3u : 0u;
        const uint16_t cap = (uint16_t)(d == 3u ? LSLAM3_MAX_LANDMARKS : LSLAM_MAX_LANDMARKS);
        const char *bad = d == 0u              ? "expected 'x y', 'id x y Pxx Pxy Pyy confirmed sightings' (planar), 'x y z' or "
                                                 "'id x y z Pxx Pxy Pxz Pyy Pyz Pzz sightings' (6-DoF)"
                          : dim != 0u && d != dim ? "a line of the other dimension than the lines before it"
                          : n == cap          ? "more landmarks than this build holds"
                                              : NULL;
        const int full = k >= 7;
        const int nm = d == 2u ? 2 : 3, np = d == 2u ? 3 : 6;
        const double seen = k == 8 ? a[7] : k == 11 ? a[10] : full ? 1.0 : 0.0;
        if (bad == NULL && full &&
            (a[0] < 0 || a[0] != (double)(uint32_t)a[0] || (d == 2u && a[6] != 0 && a[6] != 1) || seen < 0 ||
             seen > 65535 || seen != (double)(uint32_t)seen)) {
            bad = "an id and the sightings are whole numbers, confirmed 0 or 1";
        }
        if (bad != NULL) {
            fprintf(stderr, "lslam map: %s:%u: %s\n", txt, no, bad);
            rc = 1;
            break;
        }
        dim = d;
        memset(&lm[n], 0, sizeof(lm[n]));
        lm[n].confirmed = 1u;
        lm[n].hits = (uint16_t)seen;
        if (!full) {
            lm[n].id = n;
            for (int c = 0; c < nm; c++) lm[n].m[c] = (float)a[c];
            lm[n].P[0] = lm[n].P[d == 2u ? 2 : 3] = (float)(sigma * sigma);
            if (d == 3u) lm[n].P[5] = (float)(sigma * sigma);
        } else {
            lm[n].id = (uint32_t)a[0];
            for (int c = 0; c < nm; c++) lm[n].m[c] = (float)a[1 + c];
            for (int q = 0; q < np; q++) lm[n].P[q] = (float)a[1 + nm + q];
            if (d == 2u) lm[n].confirmed = (uint8_t)a[6];
        }
        n++;
    }
    fclose(fp);
    if (rc != 0) return rc;
    if (n == 0u) {
        fprintf(stderr, "lslam map: %s: no landmark in it\n", txt);
        return 1;
    }
    static uint8_t b[LSLAM_MAP_HEADER_BYTES + LSLAM_MAP_RECORD3_BYTES * MAP_ROWS_MAX];
    size_t len = 0;
    lslam_map_error_t why = LSLAM_MAP_OK;
    if (lslam_map_encode(dim, lm, n, b, sizeof(b), &len) != LSLAM_OK || lslam_map_check(b, len, NULL, &why) != LSLAM_OK) {
        fprintf(stderr, "lslam map: %s: not a map: %s\n", txt, lslam_map_error_str(why));
        return 1;
    }
    char err[1200];
    if (file_write_atomic(out, b, len, err, sizeof(err)) != 0) {
        fprintf(stderr, "lslam map: %s\n", err);
        return 1;
    }
    printf("wrote %s: %u %s landmarks, %zu bytes\n", out, (unsigned)n, dim == 2u ? "planar" : "6-DoF", len);
    return 0;
}

int cmd_map(int argc, char **argv)
{
    const size_t N = sizeof(k_map_opts) / sizeof(k_map_opts[0]);
    cli_vals_t v;
    const int rc = cli_parse(argc, argv, "map", "show FILE [--json] | import TXT|LCMLOG OUT [options] | lcm FILE OUT.lcmlog", k_map_opts, N, &v);
    if (rc != 0) return rc > 0 ? 0 : 2;
    const char *ch = cli_get(&v, k_map_opts, N, "channel");
    if (ch == NULL) ch = "LSLAM_MAP";
    if (v.n_pos == 3 && strcmp(v.pos[0], "lcm") == 0) return map_lcm(v.pos[1], v.pos[2], ch);
    if (v.n_pos == 3 && strcmp(v.pos[0], "import") == 0) {
        double sigma = 0.05;
        uint64_t dof = 2;
        const char *s = cli_get(&v, k_map_opts, N, "sigma-m");
        if (s != NULL && cli_f64("map", "sigma-m", s, 1e-6, 1e3, &sigma) != 0) return 2;
        if ((s = cli_get(&v, k_map_opts, N, "dof")) != NULL && (cli_u64("map", "dof", s, 2, 6, &dof) != 0 ||
                                                               (dof != 2 && dof != 6))) {
            fprintf(stderr, "lslam map: --dof: 2 or 6\n");
            return 2;
        }
        if (is_lcm_log(v.pos[1])) return map_import_lcm(v.pos[1], v.pos[2], ch, dof == 6 ? 3u : 2u);
        return map_import(v.pos[1], v.pos[2], sigma);
    }
    if (v.n_pos != 2 || strcmp(v.pos[0], "show") != 0) {
        fprintf(stderr, "lslam map: usage: lslam map show FILE [--json] | import TXT|LCMLOG OUT [--sigma-m S] [--dof D] "
                        "[--channel C] | lcm FILE OUT.lcmlog [--channel C]\n");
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
        printf(info.dim == 2u ? "# id x y Pxx Pxy Pyy confirmed sightings\n" : "# id x y z Pxx Pxy Pxz Pyy Pyz Pzz sightings\n");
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
            printf("], \"confirmed\": %s, \"sightings\": %u}", lm.confirmed ? "true" : "false", (unsigned)lm.hits);
        } else {
            printf("%" PRIu32, lm.id);
            for (int c = 0; c < nm; c++) printf(" %.9g", (double)lm.m[c]);
            for (int q = 0; q < np; q++) printf(" %.9g", (double)lm.P[q]);
            if (info.dim == 2u) printf(" %u", (unsigned)lm.confirmed);
            printf(" %u\n", (unsigned)lm.hits);
        }
    }
    if (json) printf("]}\n");
    const char *plot = cli_get(&v, k_map_opts, N, "plot");
    const int prc = plot != NULL ? map_plot(plot, path, b, len, &info) : 0;
    if (plot != NULL && prc == 0 && !json) printf("picture: %s\n", plot);
    free(b);
    return prc;
}
