/* The configuration files of data/ (tools/conf.h). */
#include "conf.h"
#include "params3.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#ifndef LSLAM_DATADIR
#define LSLAM_DATADIR "data"
#endif

const char *conf_dir(void)
{
    const char *e = getenv("LSLAM_CONFIG_DIR");
    if (e != NULL && e[0] != '\0') return e;
    /* an installed tool: PREFIX/bin/lslam reads PREFIX/share/lslam (never the source tree it was
     * built in, which the build's own tool reads: it has no share/lslam beside it) */
    struct stat sb;
    static char dir[PATH_MAX];
    char exe[512];
    const ssize_t n = readlink("/proc/self/exe", exe, sizeof(exe) - 1);
    if (n > 0) {
        exe[n] = '\0';
        char *slash = strrchr(exe, '/');
        if (slash != NULL) {
            *slash = '\0';
            char share[600];
            snprintf(share, sizeof(share), "%s/../share/lslam", exe);
            if (stat(share, &sb) == 0 && realpath(share, dir) != NULL) return dir;
        }
    }
    return LSLAM_DATADIR;
}

const char *conf_data_root(void)
{
    const char *e = getenv("LSLAM_DATA");
    return (e != NULL && e[0] != '\0') ? e : conf_dir();
}

static char *trim(char *s)
{
    while (isspace((unsigned char)*s)) s++;
    size_t k = strlen(s);
    while (k > 0 && isspace((unsigned char)s[k - 1])) s[--k] = '\0';
    return s;
}

/* the lines of fp, named `path` in errors */
static int read_stream(conf_t *c, FILE *fp, const char *path, char *err, size_t n)
{
    char buf[512];
    unsigned line = 0;
    size_t cap = 0;
    int rc = 0;
    while (fgets(buf, sizeof(buf), fp) != NULL) {
        line++;
        if (strchr(buf, '\n') == NULL && !feof(fp)) {
            snprintf(err, n, "%s:%u: line longer than %zu characters", path, line, sizeof(buf) - 2);
            rc = -1;
            break;
        }
        char *h = strchr(buf, '#');
        if (h != NULL) *h = '\0';
        char *s = trim(buf);
        if (*s == '\0') continue;
        char *eq = strchr(s, '=');
        if (eq == NULL) {
            snprintf(err, n, "%s:%u: expected 'key = value', got '%s'", path, line, s);
            rc = -1;
            break;
        }
        *eq = '\0';
        char *k = trim(s);
        char *v = trim(eq + 1);
        if (*k == '\0' || strlen(k) >= sizeof(c->it[0].key) || strlen(v) >= sizeof(c->it[0].val)) {
            snprintf(err, n, "%s:%u: expected 'key = value' (a key, at most %zu characters; a value of at most %zu, "
                     "empty for none)", path, line, sizeof(c->it[0].key) - 1, sizeof(c->it[0].val) - 1);
            rc = -1;
            break;
        }
        for (size_t i = 0; i < c->n; i++) {
            if (strcmp(c->it[i].key, k) == 0) {
                snprintf(err, n, "%s:%u: '%s' again (first set on line %u)", path, line, k, c->it[i].line);
                rc = -1;
                break;
            }
        }
        if (rc != 0) break;
        if (c->n == cap) {
            cap = cap ? 2 * cap : 16;
            conf_item_t *p = realloc(c->it, cap * sizeof(*p));
            if (p == NULL) {
                snprintf(err, n, "%s: out of memory", path);
                rc = -1;
                break;
            }
            c->it = p;
        }
        conf_item_t *it = &c->it[c->n++];
        snprintf(it->key, sizeof(it->key), "%s", k);
        snprintf(it->val, sizeof(it->val), "%s", v);
        it->line = line;
        it->used = 0;
    }
    if (rc != 0) conf_free(c);
    return rc;
}

int conf_read(conf_t *c, const char *path, char *err, size_t n)
{
    memset(c, 0, sizeof(*c));
    snprintf(c->path, sizeof(c->path), "%s", path);
    FILE *fp = fopen(path, "r");
    if (fp == NULL) {
        snprintf(err, n, "cannot read %s: %s", path, strerror(errno));
        return -1;
    }
    const int rc = read_stream(c, fp, path, err, n);
    fclose(fp);
    return rc;
}

int conf_read_text(conf_t *c, const char *label, const char *text, char *err, size_t n)
{
    memset(c, 0, sizeof(*c));
    snprintf(c->path, sizeof(c->path), "%s", label);
    FILE *fp = fmemopen((void *)(uintptr_t)text, strlen(text), "r");
    if (fp == NULL) {
        snprintf(err, n, "%s: cannot read the text: %s", label, strerror(errno));
        return -1;
    }
    const int rc = strlen(text) == 0 ? 0 : read_stream(c, fp, label, err, n);
    fclose(fp);
    return rc;
}

int conf_resolve(const char *arg, char *path, size_t cap)
{
    const size_t k = strlen(arg);
    const int is_file = strchr(arg, '/') != NULL || (k > 5 && strcmp(arg + k - 5, ".conf") == 0);
    const int w = is_file ? snprintf(path, cap, "%s", arg) : snprintf(path, cap, "%s/%s.conf", conf_dir(), arg);
    return (w < 0 || (size_t)w >= cap) ? -1 : 0;
}

int conf_has(const conf_t *c, const char *key)
{
    for (size_t i = 0; i < c->n; i++) {
        if (strcmp(c->it[i].key, key) == 0) return 1;
    }
    return 0;
}

void conf_free(conf_t *c)
{
    free(c->it);
    c->it = NULL;
    c->n = 0;
}

static conf_item_t *find(conf_t *c, const char *key)
{
    /* every key looked up, found or not: the names an unknown key may be a slip of */
    size_t a = 0;
    while (a < c->n_asked && strcmp(c->asked[a], key) != 0) a++;
    if (a == c->n_asked && c->n_asked < sizeof(c->asked) / sizeof(c->asked[0])) c->asked[c->n_asked++] = key;
    for (size_t i = 0; i < c->n; i++) {
        if (strcmp(c->it[i].key, key) == 0) {
            c->it[i].used = 1;
            return &c->it[i];
        }
    }
    return NULL;
}

int conf_f64(conf_t *c, const char *key, double lo, double hi, double *out, char *err, size_t n)
{
    conf_item_t *it = find(c, key);
    if (it == NULL) return 1;
    char *end = NULL;
    errno = 0;
    const double v = strtod(it->val, &end);
    if (end == it->val || *end != '\0' || errno != 0 || !isfinite(v)) {
        snprintf(err, n, "%s:%u: %s = %s: not a number", c->path, it->line, key, it->val);
        return -1;
    }
    if (!(v >= lo && v <= hi)) {
        snprintf(err, n, "%s:%u: %s = %s: must be in [%g, %g]", c->path, it->line, key, it->val, lo, hi);
        return -1;
    }
    *out = v;
    return 0;
}

/* the edit distance of a and b (keys: short), capped at 9 */
static unsigned edits(const char *a, const char *b)
{
    const size_t na = strlen(a), nb = strlen(b);
    if (na > 63 || nb > 63) return 9;
    unsigned d[64][64];
    for (size_t i = 0; i <= na; i++) d[i][0] = (unsigned)i;
    for (size_t j = 0; j <= nb; j++) d[0][j] = (unsigned)j;
    for (size_t i = 1; i <= na; i++) {
        for (size_t j = 1; j <= nb; j++) {
            unsigned m = d[i - 1][j - 1] + (a[i - 1] != b[j - 1]);
            if (d[i - 1][j] + 1 < m) m = d[i - 1][j] + 1;
            if (d[i][j - 1] + 1 < m) m = d[i][j - 1] + 1;
            d[i][j] = m;
        }
    }
    return d[na][nb] > 9 ? 9 : d[na][nb];
}

void conf_missing(const conf_t *c, const char *key, const char *what, char *err, size_t n)
{
    /* a key of the file that no look-up has used and that is a slip of this one: name its line */
    for (size_t i = 0; i < c->n; i++) {
        if (!c->it[i].used && edits(c->it[i].key, key) <= 2) {
            snprintf(err, n, "%s:%u: unknown key '%s': did you mean '%s'? (%s is required%s)", c->path,
                     c->it[i].line, c->it[i].key, key, key, what);
            return;
        }
    }
    snprintf(err, n, "%s: '%s' is missing%s", c->path, key, what);
}

int conf_need_f64(conf_t *c, const char *key, double lo, double hi, double *out, char *err, size_t n)
{
    const int rc = conf_f64(c, key, lo, hi, out, err, n);
    if (rc == 1) conf_missing(c, key, "", err, n);
    return rc == 0 ? 0 : -1;
}

int conf_uint(conf_t *c, const char *key, unsigned lo, unsigned hi, unsigned *out, char *err, size_t n)
{
    conf_item_t *it = find(c, key);
    if (it == NULL) return 1;
    char *end = NULL;
    errno = 0;
    const unsigned long v = strtoul(it->val, &end, 10);
    if (end == it->val || *end != '\0' || errno != 0 || it->val[0] == '-' || v < lo || v > hi) {
        snprintf(err, n, "%s:%u: %s = %s: must be a whole number in [%u, %u]", c->path, it->line, key, it->val, lo,
                 hi);
        return -1;
    }
    *out = (unsigned)v;
    return 0;
}

int conf_str(conf_t *c, const char *key, const char **out)
{
    conf_item_t *it = find(c, key);
    if (it == NULL) return 1;
    *out = it->val;
    return 0;
}

int conf_check_unused(const conf_t *c, char *err, size_t n)
{
    for (size_t i = 0; i < c->n; i++) {
        if (!c->it[i].used) {
            /* a slip of a key the reader knows (two edits at most): name it */
            const char *near = NULL;
            for (size_t a = 0; a < c->n_asked && near == NULL; a++) {
                if (edits(c->it[i].key, c->asked[a]) <= 2) near = c->asked[a];
            }
            if (near != NULL) {
                snprintf(err, n, "%s:%u: unknown key '%s': did you mean '%s'?", c->path, c->it[i].line, c->it[i].key,
                         near);
            } else {
                snprintf(err, n, "%s:%u: unknown key '%s'", c->path, c->it[i].line, c->it[i].key);
            }
            return -1;
        }
    }
    return 0;
}

/* a car's geometry: from the keys of c (a vehicle file, or a file that gives its vehicle inline) */
static int car_keys(conf_t *c, lslam_vehicle_t *car, char *err, size_t n)
{
    double L, H, a, b;
    if (conf_need_f64(c, "wheelbase_m", 0.1, 100.0, &L, err, n) != 0 ||
        conf_need_f64(c, "encoder_offset_m", 0.0, 100.0, &H, err, n) != 0 ||
        conf_need_f64(c, "laser_ahead_m", -100.0, 100.0, &a, err, n) != 0 ||
        conf_need_f64(c, "laser_left_m", -100.0, 100.0, &b, err, n) != 0) {
        return -1;
    }
    *car = lslam_car_acfr();
    car->L_m = (float)L;
    car->H_m = (float)H;
    car->a_m = (float)a;
    car->b_m = (float)b;
    return 0;
}

/* a vehicle file: the car's geometry */
static int conf_vehicle(const char *name, lslam_vehicle_t *car, char *err, size_t n)
{
    for (const char *p = name; *p; p++) {
        if (!(isalnum((unsigned char)*p) || *p == '-' || *p == '_')) {
            snprintf(err, n, "vehicle '%s': letters, digits, '-' and '_' only", name);
            return -1;
        }
    }
    char path[600];
    snprintf(path, sizeof(path), "%s/vehicles/%s.conf", conf_dir(), name);
    conf_t c;
    if (conf_read(&c, path, err, n) != 0) return -1;
    const int rc = car_keys(&c, car, err, n) == 0 && conf_check_unused(&c, err, n) == 0 ? 0 : -1;
    conf_free(&c);
    return rc;
}

/* the line of key in c (0: absent) */
static unsigned line_of(const conf_t *c, const char *key)
{
    for (size_t i = 0; i < c->n; i++)
        if (strcmp(c->it[i].key, key) == 0) return c->it[i].line;
    return 0;
}

/* the settings a dataset file and the live process's file share: vehicle (a file's name, or its
 * geometry inline), detector, noise, range, field of view, association, tentative landmarks */
static int read_common(conf_t *c, log_meta_t *m, char *err, size_t n)
{
    const char *veh = NULL;
    const char *det = NULL;
    double deg[2];
    unsigned promote = 0, del = 0, window = 0;
    if (conf_str(c, "vehicle", &veh) == 0) {
        if (conf_has(c, "wheelbase_m")) {
            snprintf(err, n, "%s:%u: the vehicle is given twice: by name (line %u) and inline", c->path,
                     line_of(c, "wheelbase_m"), line_of(c, "vehicle"));
            return -1;
        }
        if (conf_vehicle(veh, &m->vehicle, err, n) != 0) return -1;
    } else if (conf_has(c, "wheelbase_m")) {
        if (car_keys(c, &m->vehicle, err, n) != 0) return -1;
    } else {
        conf_missing(c, "vehicle", " (a file of vehicles/, or the car's wheelbase_m, encoder_offset_m, laser_ahead_m "
                     "and laser_left_m inline)", err, n);
        return -1;
    }
    if (conf_str(c, "detector", &det) != 0) {
        conf_missing(c, "detector", " (trees or reflectors)", err, n);
        return -1;
    }
    if (strcmp(det, "trees") != 0 && strcmp(det, "reflectors") != 0) {
        snprintf(err, n, "%s:%u: detector = %s: must be trees or reflectors", c->path, line_of(c, "detector"), det);
        return -1;
    }
    if (conf_need_f64(c, "sigma_speed_mps", 1e-4, 10.0, &m->sigma_v, err, n) != 0 ||
        conf_need_f64(c, "sigma_steer_deg", 1e-3, 45.0, &deg[0], err, n) != 0 ||
        conf_need_f64(c, "sigma_range_m", 1e-4, 10.0, &m->sigma_range, err, n) != 0 ||
        conf_need_f64(c, "sigma_bearing_deg", 1e-3, 45.0, &deg[1], err, n) != 0 ||
        conf_need_f64(c, "max_range_m", 1.0, 1000.0, &m->max_range, err, n) != 0 ||
        conf_need_f64(c, "fov_deg", 1.0, 360.0, &m->fov, err, n) != 0 ||
        conf_need_f64(c, "gate_chi2", 0.01, 1e6, &m->gate_chi2, err, n) != 0 ||
        conf_need_f64(c, "new_chi2", m->gate_chi2, 1e6, &m->new_chi2, err, n) != 0 ||
        conf_uint(c, "promote_hits", 1, 255, &promote, err, n) < 0 ||
        conf_uint(c, "delete_misses", 0, 255, &del, err, n) < 0) {
        return -1;
    }
    const int wrc = conf_uint(c, "promote_scans", 0, 255, &window, err, n);
    if (wrc < 0) return -1;
    unsigned retire = 0;
    if (conf_uint(c, "retire_misses", 0, 255, &retire, err, n) < 0) return -1;
    m->retire_misses = retire;
    unsigned band = 0;
    double sep = 0.5;
    if (conf_uint(c, "band_new_scans", 0, 255, &band, err, n) < 0 ||
        conf_f64(c, "band_new_sep_m", 0.0, 1000.0, &sep, err, n) < 0) {
        return -1;
    }
    if (band == 0 && conf_has(c, "band_new_sep_m")) {
        if (conf_has(c, "band_new_scans")) {
            snprintf(err, n, "%s:%u: band_new_sep_m with band_new_scans = 0 (line %u): the band's new landmarks are off",
                     c->path, line_of(c, "band_new_sep_m"), line_of(c, "band_new_scans"));
        } else {
            snprintf(err, n, "%s:%u: band_new_sep_m is for the band's new landmarks: give band_new_scans too", c->path,
                     line_of(c, "band_new_sep_m"));
        }
        return -1;
    }
    m->band_new_scans = band;
    m->band_new_sep_m = sep;
    m->has_promote_scans = wrc == 0;
    m->promote_scans = window;
    m->sigma_steer = deg[0] * M_PI / 180.0;
    m->sigma_bearing = deg[1] * M_PI / 180.0;
    m->fov *= M_PI / 180.0;
    m->promote_hits = promote;
    m->delete_misses = del;
    m->detector = strcmp(det, "trees") == 0 ? DETECTOR_TREES : DETECTOR_REFLECTORS;
    return 0;
}

static int dataset_from(conf_t *c, log_meta_t *m, double *start_fit_m, char *err, size_t n)
{
    return read_common(c, m, err, n) == 0 && conf_need_f64(c, "start_fit_m", 1.0, 1000.0, start_fit_m, err, n) == 0 &&
                   conf_check_unused(c, err, n) == 0
               ? 0
               : -1;
}

int conf_dataset(const char *name, log_meta_t *m, double *start_fit_m, char *err, size_t n)
{
    char path[600];
    snprintf(path, sizeof(path), "%s/%s.conf", conf_dir(), name);
    conf_t c;
    if (conf_read(&c, path, err, n) != 0) return -1;
    const int rc = dataset_from(&c, m, start_fit_m, err, n);
    conf_free(&c);
    return rc;
}

/* a string value of at most cap - 1 characters (absent: def) */
static int conf_copy(conf_t *c, const char *key, char *dst, size_t cap, const char *def, char *err, size_t n)
{
    const char *v = NULL;
    if (conf_str(c, key, &v) != 0) v = def;
    if (strlen(v) >= cap) {
        snprintf(err, n, "%s:%u: %s = %s: at most %zu characters", c->path, line_of(c, key), key, v, cap - 1);
        return -1;
    }
    snprintf(dst, cap, "%s", v);
    return 0;
}

/* the live process's settings beyond the common ones, each with its default */
static int live_from(conf_t *c, live_conf_t *lc, char *err, size_t n)
{
    unsigned particles = 20, window = 50, period = 0, scan_period = 250, map_every = 10, max_updates = 0, joint = 0;
    unsigned silent = 2000;
    double seed = 1, heading_deg = 0;
    double step_line = -1, trigger_line = -1;
    lc->map_wait_ms = 10000;
    if (conf_copy(c, "filter", lc->filter, sizeof(lc->filter), "lslam", err, n) != 0 ||
        conf_uint(c, "particles", 1, LSLAM_MAX_PARTICLES, &particles, err, n) < 0 ||
        conf_uint(c, "max_updates", 0, LSLAM_MAX_OBS, &max_updates, err, n) < 0 ||
        conf_uint(c, "joint_compat", 0, 2, &joint, err, n) < 0 ||
        conf_f64(c, "seed", 0, 9007199254740992.0, &seed, err, n) < 0 ||
        conf_f64(c, "start_x_m", -1e7, 1e7, &lc->start[0], err, n) < 0 ||
        conf_f64(c, "start_y_m", -1e7, 1e7, &lc->start[1], err, n) < 0 ||
        conf_f64(c, "start_heading_deg", -360, 360, &heading_deg, err, n) < 0 ||
        conf_copy(c, "can_interface", lc->can_interface, sizeof(lc->can_interface), "", err, n) != 0 ||
        conf_copy(c, "lcm_url", lc->lcm_url, sizeof(lc->lcm_url), "", err, n) != 0 ||
        conf_copy(c, "lidar_channel", lc->lidar_channel, sizeof(lc->lidar_channel), "LIDAR", err, n) != 0 ||
        conf_copy(c, "features_channel", lc->features_channel, sizeof(lc->features_channel), "FEATURES", err, n) != 0 ||
        conf_copy(c, "pose_channel", lc->pose_channel, sizeof(lc->pose_channel), "LSLAM_POSE", err, n) != 0 ||
        conf_copy(c, "map_channel", lc->map_channel, sizeof(lc->map_channel), "LSLAM_MAP", err, n) != 0 ||
        conf_copy(c, "status_channel", lc->status_channel, sizeof(lc->status_channel), "LSLAM_STATUS", err, n) != 0 ||
        conf_copy(c, "drive_channel", lc->drive_channel, sizeof(lc->drive_channel), "LSLAM_DRIVE", err, n) != 0 ||
        conf_uint(c, "window_ms", 0, 10000, &window, err, n) < 0 ||
        conf_uint(c, "period_ms", 0, 60000, &period, err, n) < 0 ||
        conf_uint(c, "scan_period_ms", 1, 60000, &scan_period, err, n) < 0 ||
        conf_uint(c, "map_every", 1, 1000000, &map_every, err, n) < 0 ||
        conf_uint(c, "sensor_timeout_ms", 0, 600000, &silent, err, n) < 0 ||
        conf_copy(c, "gpio_chip", lc->gpio_chip, sizeof(lc->gpio_chip), "", err, n) != 0 ||
        conf_copy(c, "map_file", lc->map_file, sizeof(lc->map_file), "", err, n) != 0 ||
        conf_uint(c, "map_at_start", 0, 1, &lc->map_at_start, err, n) < 0 ||
        conf_uint(c, "map_at_exit", 0, 1, &lc->map_at_exit, err, n) < 0 ||
        conf_copy(c, "map_in_channel", lc->map_in_channel, sizeof(lc->map_in_channel), "", err, n) != 0 ||
        conf_uint(c, "map_wait_ms", 0, 3600000, &lc->map_wait_ms, err, n) < 0 ||
        conf_copy(c, "checkpoint_file", lc->checkpoint_file, sizeof(lc->checkpoint_file), "", err, n) != 0 ||
        conf_uint(c, "checkpoint_every", 0, 100000000, &lc->checkpoint_every, err, n) < 0 ||
        conf_uint(c, "resume", 0, 1, &lc->resume, err, n) < 0 ||
        conf_f64(c, "gpio_step_line", -1, 1023, &step_line, err, n) < 0 ||
        conf_f64(c, "gpio_trigger_line", -1, 1023, &trigger_line, err, n) < 0) {
        return -1;
    }
    if ((step_line >= 0 || trigger_line >= 0) && lc->gpio_chip[0] == '\0') {
        snprintf(err, n, "%s:%u: a GPIO line is given but no gpio_chip", c->path,
                 line_of(c, step_line >= 0 ? "gpio_step_line" : "gpio_trigger_line"));
        return -1;
    }
    if (step_line != floor(step_line) || trigger_line != floor(trigger_line)) {
        snprintf(err, n, "%s:%u: GPIO lines are whole numbers", c->path,
                 line_of(c, step_line != floor(step_line) ? "gpio_step_line" : "gpio_trigger_line"));
        return -1;
    }
    if (seed != floor(seed)) {
        snprintf(err, n, "%s:%u: seed = %.17g: a whole number", c->path, line_of(c, "seed"), seed);
        return -1;
    }
    lc->particles = particles;
    lc->max_updates = max_updates;
    lc->joint_compat = joint;
    lc->seed = (uint64_t)seed;
    lc->start[2] = heading_deg * M_PI / 180.0;
    lc->window_ms = window;
    lc->period_ms = period;
    lc->scan_period_ms = scan_period;
    lc->map_every = map_every;
    lc->sensor_timeout_ms = silent;
    lc->gpio_step_line = (int)step_line;
    lc->gpio_trigger_line = (int)trigger_line;
    return 0;
}

/* dof = 6: the live keys, the start in 3-D, the 6-DoF channels and every parameter of the 6-DoF
 * filter by its name (tools/params3.h); the planar vehicle, laser and CAN keys refused */
static int live3_from(conf_t *c, live_conf_t *lc, char *err, size_t n)
{
    static const char *const planar[] = {"vehicle", "detector", "wheelbase_m", "encoder_offset_m", "laser_ahead_m",
                                         "laser_left_m", "sigma_speed_mps", "sigma_steer_deg",
                                         "sigma_bearing_deg", "max_range_m", "fov_deg", "promote_hits",
                                         "delete_misses", "promote_scans", "lidar_channel", "features_channel"};
    for (size_t i = 0; i < sizeof(planar) / sizeof(planar[0]); i++) {
        if (conf_has(c, planar[i])) {
            snprintf(err, n, "%s:%u: '%s' is a planar drive's setting: with dof = 6 the 6-DoF filter's parameters are "
                             "given by their names (docs/configuration.md)", c->path, line_of(c, planar[i]), planar[i]);
            return -1;
        }
    }
    double z = 0.0, pitch = 0.0, roll = 0.0;
    if (live_from(c, lc, err, n) != 0 || conf_f64(c, "start_z_m", -1e7, 1e7, &z, err, n) < 0 ||
        conf_f64(c, "start_pitch_deg", -90, 90, &pitch, err, n) < 0 ||
        conf_f64(c, "start_roll_deg", -360, 360, &roll, err, n) < 0 ||
        conf_copy(c, "controls3_channel", lc->controls3_channel, sizeof(lc->controls3_channel), "CONTROLS3", err, n) !=
            0 ||
        conf_copy(c, "features3d_channel", lc->features3d_channel, sizeof(lc->features3d_channel), "FEATURES3D", err,
                  n) != 0 ||
        conf_copy(c, "points3d_channel", lc->points3d_channel, sizeof(lc->points3d_channel), "POINTS3D", err, n) != 0) {
        return -1;
    }
    if (lc->can_interface[0] != '\0') {
        snprintf(err, n, "%s:%u: can_interface = %s: a 6-DoF drive's controls come over LCM (controls3_t on %s), "
                         "not CAN: leave it empty", c->path, line_of(c, "can_interface"), lc->can_interface,
                 lc->controls3_channel);
        return -1;
    }
    lslam3_params_t *p = &lc->prm3;
    lslam3_params_default(p);
    for (size_t i = 0; i < c->n; i++) {
        conf_item_t *it = &c->it[i];
        if (it->used) continue;
        if (strcmp(it->key, "n_particles") == 0 || strcmp(it->key, "kind") == 0) {
            snprintf(err, n, "%s:%u: '%s': the file says it as '%s'", c->path, it->line, it->key,
                     it->key[0] == 'k' ? "filter" : "particles");
            return -1;
        }
        const int r = params3_set(p, it->key, it->val);
        if (r < 0) {
            snprintf(err, n, "%s:%u: %s = %s: not a value of this setting", c->path, it->line, it->key, it->val);
            return -1;
        }
        if (r == 0) it->used = 1;
    }
    if (lslam_filter_parse(lc->filter, &p->kind) != LSLAM_OK || p->kind == LSLAM_FILTER_LSLAM_PAPER) {
        snprintf(err, n, "%s:%u: filter = %s: the 6-DoF filters are lslam, lslam-exact, fastslam1 and fastslam2",
                 c->path, line_of(c, "filter"), lc->filter);
        return -1;
    }
    p->n_particles = (uint16_t)lc->particles;
    p->max_updates = (uint16_t)lc->max_updates;
    p->joint_compat = (uint8_t)lc->joint_compat;
    /* the start: the position, and the rotation body to world R = Rz(heading) Ry(pitch) Rx(roll) */
    const double y = lc->start[2], pt = pitch * M_PI / 180.0, r = roll * M_PI / 180.0;
    const double cy = cos(y), sy = sin(y), cp = cos(pt), sp = sin(pt), cr = cos(r), sr = sin(r);
    const double R[9] = {cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
                         sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
                         -sp,     cp * sr,                cp * cr};
    lc->start_p[0] = (float)lc->start[0];
    lc->start_p[1] = (float)lc->start[1];
    lc->start_p[2] = (float)z;
    for (int i = 0; i < 9; i++) lc->start_R[i] = (float)R[i];
    lc->dof = 6;
    return 0;
}

static int live_conf(conf_t *c, live_conf_t *lc, char *err, size_t n)
{
    memset(lc, 0, sizeof(*lc));
    unsigned dof = 2;
    if (conf_uint(c, "dof", 2, 6, &dof, err, n) < 0) return -1;
    if (dof != 2 && dof != 6) {
        snprintf(err, n, "%s:%u: dof = %u: 2 (a planar drive) or 6", c->path, line_of(c, "dof"), dof);
        return -1;
    }
    lc->dof = 2;
    const int rc = dof == 6 ? live3_from(c, lc, err, n)
                   : read_common(c, &lc->meta, err, n) == 0 && live_from(c, lc, err, n) == 0 &&
                           conf_uint(c, "localise", 0, 1, &lc->localise, err, n) >= 0
                       ? 0
                       : -1;
    if (rc == 0 && (lc->resume || lc->checkpoint_every) && lc->checkpoint_file[0] == '\0') {
        snprintf(err, n, "%s:%u: a checkpoint is asked for but no checkpoint_file given", c->path,
                 line_of(c, lc->resume ? "resume" : "checkpoint_every"));
        return -1;
    }
    if (rc == 0 && lc->resume && (lc->map_at_start || lc->map_in_channel[0] != '\0')) {
        snprintf(err, n, "%s:%u: resume takes the filter as its checkpoint has it: no start map (map_at_start, "
                         "map_in_channel) with it", c->path, line_of(c, "resume"));
        return -1;
    }
    if (rc == 0 && lc->map_at_start && lc->map_in_channel[0] != '\0') {
        snprintf(err, n, "%s:%u: map_at_start and map_in_channel both give the start's map: one of them", c->path,
                 line_of(c, "map_in_channel"));
        return -1;
    }
    if (rc == 0 && (lc->map_at_start || lc->map_at_exit) && lc->map_file[0] == '\0') {
        snprintf(err, n, "%s:%u: a map at start or exit is asked for but no map_file given", c->path,
                 line_of(c, lc->map_at_start ? "map_at_start" : "map_at_exit"));
        return -1;
    }
    return rc == 0 && conf_check_unused(c, err, n) == 0 ? 0 : -1;
}

int conf_live(const char *path, live_conf_t *lc, char *err, size_t n)
{
    conf_t c;
    if (conf_read(&c, path, err, n) != 0) return -1;
    const int rc = live_conf(&c, lc, err, n);
    conf_free(&c);
    return rc;
}

int conf_live_text(const char *label, const char *text, live_conf_t *lc, char *err, size_t n)
{
    conf_t c;
    if (conf_read_text(&c, label, text, err, n) != 0) return -1;
    const int rc = live_conf(&c, lc, err, n);
    conf_free(&c);
    return rc;
}

int conf_any(const char *path, live_conf_t *lc, int *is_dataset, char *err, size_t n)
{
    conf_t c;
    if (conf_read(&c, path, err, n) != 0) return -1;
    int rc;
    *is_dataset = conf_has(&c, "start_fit_m");
    if (*is_dataset) {
        /* a dataset's file: its settings, the live process's defaults for the rest */
        double fit;
        memset(lc, 0, sizeof(*lc));
        rc = dataset_from(&c, &lc->meta, &fit, err, n);
        if (rc == 0) {
            conf_t none;
            memset(&none, 0, sizeof(none));
            snprintf(none.path, sizeof(none.path), "%s", path);
            rc = live_from(&none, lc, err, n);
        }
    } else {
        rc = live_conf(&c, lc, err, n);
    }
    conf_free(&c);
    return rc;
}

/* one number as the configuration files write it: the shortest that reads back to v */
static void put_num(FILE *fp, const char *key, double v)
{
    char buf[40];
    for (int prec = 1; prec <= 17; prec++) {
        snprintf(buf, sizeof(buf), "%.*g", prec, v);
        if (strtod(buf, NULL) == v) break;
    }
    fprintf(fp, "%s = %s\n", key, buf);
}

int conf_write_drive(FILE *fp, const log_meta_t *m, const lslam_params_t *prm, const double start[3])
{
    fprintf(fp, "# the settings this drive was recorded with (lslam_msg.drive_t; docs/configuration.md)\n");
    put_num(fp, "wheelbase_m", (double)m->vehicle.L_m);
    put_num(fp, "encoder_offset_m", (double)m->vehicle.H_m);
    put_num(fp, "laser_ahead_m", (double)m->vehicle.a_m);
    put_num(fp, "laser_left_m", (double)m->vehicle.b_m);
    fprintf(fp, "detector = %s\n", m->detector == DETECTOR_REFLECTORS ? "reflectors" : "trees");
    put_num(fp, "sigma_speed_mps", m->sigma_v);
    put_num(fp, "sigma_steer_deg", m->sigma_steer * 180.0 / M_PI);
    put_num(fp, "sigma_range_m", m->sigma_range);
    put_num(fp, "sigma_bearing_deg", m->sigma_bearing * 180.0 / M_PI);
    put_num(fp, "max_range_m", m->max_range);
    put_num(fp, "fov_deg", m->fov * 180.0 / M_PI);
    /* the association's thresholds and the tentative rule as the filter uses them (a log that
     * leaves them to the filter's defaults gets those written out) */
    put_num(fp, "gate_chi2", (double)prm->gate_chi2);
    put_num(fp, "new_chi2", (double)prm->new_chi2);
    fprintf(fp, "promote_hits = %u\n", (unsigned)prm->promote_hits);
    fprintf(fp, "delete_misses = %u\n", (unsigned)prm->delete_misses);
    fprintf(fp, "promote_scans = %u\n", (unsigned)prm->promote_scans);
    fprintf(fp, "retire_misses = %u\n", (unsigned)prm->retire_misses);
    if (prm->band_new_scans != 0u) {
        fprintf(fp, "band_new_scans = %u\n", (unsigned)prm->band_new_scans);
        put_num(fp, "band_new_sep_m", (double)prm->band_new_sep_m);
    }
    if (prm->localise != 0u) {
        fprintf(fp, "localise = 1\n"); /* on a map: a replay needs it (--map) */
    }
    put_num(fp, "start_x_m", start[0]);
    put_num(fp, "start_y_m", start[1]);
    put_num(fp, "start_heading_deg", start[2] * 180.0 / M_PI);
    return ferror(fp) ? -1 : 0;
}

void describe_param_error(char *buf, size_t n, const lslam_param_error_t *w, lslam_status_t st)
{
    if (w == NULL || w->field == NULL) {
        snprintf(buf, n, "%s", lslam_status_str(st));
        return;
    }
    const lslam_param_error_t why = *w;
    char range[64];
    if (why.max >= 3.0e38f) {
        snprintf(range, sizeof(range), "must be %s %g", why.min_open ? ">" : ">=", (double)why.min);
    } else {
        snprintf(range, sizeof(range), "must be in %s%g, %g%s", why.min_open ? "(" : "[", (double)why.min,
                 (double)why.max, why.max_open ? ")" : "]");
    }
    snprintf(buf, n, "parameter %s = %g: %s%s%s", why.field, (double)why.value, range, why.note ? " - " : "",
             why.note ? why.note : "");
}
