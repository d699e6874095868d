/* The 6-DoF filter's parameters as text (tools/params3.h): each named as its member of
 * lslam3_params_t (a vector's components _x, _y, _z before the unit). */
#include "params3.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    const char *name;
    char type; /* f float, h uint16, w uint32, b uint8, k the filter's kind, m the motion model */
    size_t off;
} p3_field_t;

#define P3F(nm, t, member) {nm, t, offsetof(lslam3_params_t, member)}
static const p3_field_t k_fields[] = {
    P3F("n_particles", 'h', n_particles), P3F("kind", 'k', kind), P3F("motion", 'm', motion),
    P3F("sigma_v_x_mps", 'f', sigma_v_mps[0]), P3F("sigma_v_y_mps", 'f', sigma_v_mps[1]), P3F("sigma_v_z_mps", 'f', sigma_v_mps[2]),
    P3F("sigma_w_x_rps", 'f', sigma_w_rps[0]), P3F("sigma_w_y_rps", 'f', sigma_w_rps[1]), P3F("sigma_w_z_rps", 'f', sigma_w_rps[2]),
    P3F("sigma_range_m", 'f', sigma_range_m), P3F("sigma_az_rad", 'f', sigma_az_rad), P3F("sigma_el_rad", 'f', sigma_el_rad),
    P3F("known_association", 'b', known_association), P3F("gate_chi2", 'f', gate_chi2), P3F("new_chi2", 'f', new_chi2),
    P3F("resample_ess_frac", 'f', resample_ess_frac), P3F("max_speed_mps", 'f', max_speed_mps),
    P3F("max_rate_rps", 'f', max_rate_rps), P3F("max_obs_range_m", 'f', max_obs_range_m),
    P3F("min_obs_range_m", 'f', min_obs_range_m), P3F("min_point_sigma_m", 'f', min_point_sigma_m),
    P3F("max_gap_ms", 'w', max_gap_ms), P3F("max_updates", 'h', max_updates), P3F("active_slots", 'h', active_slots),
    P3F("active_window", 'h', active_window), P3F("ci_w_min", 'f', ci_w_min), P3F("ci_w_max", 'f', ci_w_max),
    P3F("ci_split", 'b', ci_split), P3F("rotation_proposal", 'b', rotation_proposal),
    P3F("sampled_association", 'b', sampled_association), P3F("joint_compat", 'b', joint_compat),
    P3F("localise", 'b', localise), P3F("retire_misses", 'b', retire_misses), P3F("retire_chi2", 'f', retire_chi2),
    P3F("revisit_min", 'b', revisit_min), P3F("revisit_radius_m", 'f', revisit_radius_m),
    P3F("revisit_tol_m", 'f', revisit_tol_m), P3F("revisit_old_scans", 'h', revisit_old_scans),
    P3F("revisit_young_scans", 'h', revisit_young_scans), P3F("revisit_drift", 'f', revisit_drift),
    P3F("promote_hits", 'b', promote_hits), P3F("promote_scans", 'b', promote_scans),
    P3F("delete_misses", 'b', delete_misses), P3F("view_range_m", 'f', view_range_m),
    P3F("view_az_rad", 'f', view_az_rad), P3F("view_el_rad", 'f', view_el_rad),
    P3F("view_yaw_rad", 'f', view_yaw_rad), P3F("view_pitch_rad", 'f', view_pitch_rad),
    P3F("view_margin_m", 'f', view_margin_m), P3F("p_detect", 'f', p_detect),
    P3F("p_redetect", 'f', p_redetect), P3F("band_new_scans", 'b', band_new_scans),
    P3F("band_new_sep_m", 'f', band_new_sep_m),
};
#define N_FIELDS (sizeof(k_fields) / sizeof(k_fields[0]))

static int field_of(const char *name)
{
    for (size_t i = 0; i < N_FIELDS; i++) {
        if (strcmp(name, k_fields[i].name) == 0) return (int)i;
    }
    return -1;
}

int params3_set(lslam3_params_t *prm, const char *name, const char *val)
{
    const int i = field_of(name);
    if (i < 0) return 1;
    char *at = (char *)prm + k_fields[i].off;
    char *end = NULL;
    errno = 0;
    switch (k_fields[i].type) {
    case 'f': {
        const float x = strtof(val, &end);
        if (end == val || *end != '\0' || errno != 0 || !isfinite(x)) return -1;
        memcpy(at, &x, sizeof(x));
        return 0;
    }
    case 'k': {
        lslam_filter_kind_t x;
        if (lslam_filter_parse(val, &x) != LSLAM_OK) return -1;
        memcpy(at, &x, sizeof(x));
        return 0;
    }
    case 'm':
        if (strcmp(val, "rigid") == 0 || strcmp(val, "airplane") == 0) {
            const uint32_t y = val[0] == 'r' ? LSLAM3_MOTION_RIGID : LSLAM3_MOTION_AIRPLANE;
            memcpy(at, &y, sizeof(y));
            return 0;
        }
        break; /* or its number */
    default: break;
    }
    const unsigned long x = strtoul(val, &end, 10);
    const char t = k_fields[i].type;
    const unsigned long hi = t == 'b' ? 255ul : t == 'h' ? 65535ul : 4294967295ul;
    if (end == val || *end != '\0' || errno != 0 || x > hi || val[0] == '-') return -1;
    if (t == 'b') {
        const uint8_t y = (uint8_t)x;
        memcpy(at, &y, sizeof(y));
    } else if (t == 'h') {
        const uint16_t y = (uint16_t)x;
        memcpy(at, &y, sizeof(y));
    } else {
        const uint32_t y = (uint32_t)x;
        memcpy(at, &y, sizeof(y));
    }
    return 0;
}

static void put(char *buf, size_t cap, size_t *len, const char *fmt, ...) __attribute__((format(printf, 4, 5)));
static void put(char *buf, size_t cap, size_t *len, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    const int k = vsnprintf(buf + *len, *len < cap ? cap - *len : 0, fmt, ap);
    va_end(ap);
    if (k > 0) *len += (size_t)k;
}

size_t params3_text(const lslam3_params_t *prm, const float p0[3], const float R0[9], char *buf, size_t cap)
{
    size_t len = 0;
    put(buf, cap, &len, "dof 6\n");
    for (size_t i = 0; i < N_FIELDS; i++) {
        const char *at = (const char *)prm + k_fields[i].off;
        switch (k_fields[i].type) {
        case 'f': {
            float x;
            memcpy(&x, at, sizeof(x));
            put(buf, cap, &len, "%s %.9g\n", k_fields[i].name, (double)x);
            break;
        }
        case 'h': {
            uint16_t x;
            memcpy(&x, at, sizeof(x));
            put(buf, cap, &len, "%s %u\n", k_fields[i].name, (unsigned)x);
            break;
        }
        case 'w':
        case 'm': {
            uint32_t x;
            memcpy(&x, at, sizeof(x));
            put(buf, cap, &len, "%s %" PRIu32 "\n", k_fields[i].name, x);
            break;
        }
        case 'b': {
            uint8_t x;
            memcpy(&x, at, sizeof(x));
            put(buf, cap, &len, "%s %u\n", k_fields[i].name, (unsigned)x);
            break;
        }
        default: {
            lslam_filter_kind_t x;
            memcpy(&x, at, sizeof(x));
            put(buf, cap, &len, "%s %s\n", k_fields[i].name, lslam_filter_name(x));
            break;
        }
        }
    }
    put(buf, cap, &len, "start_p %.9g %.9g %.9g\n", (double)p0[0], (double)p0[1], (double)p0[2]);
    put(buf, cap, &len, "start_R");
    for (int i = 0; i < 9; i++) put(buf, cap, &len, " %.9g", (double)R0[i]);
    put(buf, cap, &len, "\n");
    return len < cap ? len : cap - 1u;
}

/* the start's numbers: np finite floats and nothing else */
static int start_of(const char *val, float *out, int np)
{
    const char *q = val;
    char *end = NULL;
    for (int i = 0; i < np; i++) {
        errno = 0;
        out[i] = strtof(q, &end);
        if (end == q || errno != 0 || !isfinite(out[i])) return -1;
        q = end;
    }
    while (*q == ' ') q++;
    return *q == '\0' ? 0 : -1;
}

int params3_parse(const char *label, const char *text, lslam3_params_t *prm, float p0[3], float R0[9], char *err,
                  size_t errlen)
{
    lslam3_params_default(prm);
    unsigned char seen[N_FIELDS + 2];
    memset(seen, 0, sizeof(seen));
    const char *s = text;
    size_t line = 0;
    while (*s != '\0') {
        line++;
        const char *e = strchr(s, '\n');
        const size_t len = e != NULL ? (size_t)(e - s) : strlen(s);
        char ln[512];
        if (len >= sizeof(ln)) {
            snprintf(err, errlen, "%s: line %zu: too long", label, line);
            return -1;
        }
        memcpy(ln, s, len);
        ln[len] = '\0';
        s = e != NULL ? e + 1 : s + len;
        char key[64];
        int used = 0;
        if (sscanf(ln, "%63s %n", key, &used) != 1) continue; /* a blank line */
        const char *val = ln + used;
        int ok;
        size_t idx = N_FIELDS + 2; /* dof: not counted */
        if (strcmp(key, "dof") == 0) {
            ok = strcmp(val, "6") == 0;
        } else if (strcmp(key, "start_p") == 0) {
            ok = start_of(val, p0, 3) == 0;
            idx = N_FIELDS;
        } else if (strcmp(key, "start_R") == 0) {
            ok = start_of(val, R0, 9) == 0;
            idx = N_FIELDS + 1;
        } else {
            const int r = params3_set(prm, key, val);
            if (r == 1) {
                snprintf(err, errlen, "%s: line %zu: unknown setting '%s'", label, line, key);
                return -1;
            }
            ok = r == 0;
            idx = (size_t)field_of(key);
        }
        if (!ok) {
            snprintf(err, errlen, "%s: line %zu: bad value for '%s': '%s'", label, line, key, val);
            return -1;
        }
        if (idx < N_FIELDS + 2) {
            if (seen[idx]) {
                snprintf(err, errlen, "%s: line %zu: '%s' given twice", label, line, key);
                return -1;
            }
            seen[idx] = 1;
        }
    }
    for (size_t i = 0; i < N_FIELDS + 2; i++) {
        /* a drive recorded before retirement, the revisit registration, the tentative landmarks,
         * their negative evidence and the band's new landmarks existed ran without them: their
         * keys may be absent (the defaults: off) */
        const int later = i < N_FIELDS && (strcmp(k_fields[i].name, "retire_misses") == 0 ||
                                           strcmp(k_fields[i].name, "retire_chi2") == 0 ||
                                           strncmp(k_fields[i].name, "promote_", 8) == 0 ||
                                           strncmp(k_fields[i].name, "revisit_", 8) == 0 ||
                                           strcmp(k_fields[i].name, "delete_misses") == 0 ||
                                           strncmp(k_fields[i].name, "p_", 2) == 0 ||
                                           strncmp(k_fields[i].name, "band_", 5) == 0 ||
                                           strncmp(k_fields[i].name, "view_", 5) == 0);
        if (!seen[i] && !later) {
            snprintf(err, errlen, "%s: the setting '%s' is missing", label,
                     i < N_FIELDS ? k_fields[i].name : i == N_FIELDS ? "start_p" : "start_R");
            return -1;
        }
    }
    return 0;
}
