#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void print_help(const char *cmd, const char *usage, const cli_opt_t *spec, size_t n)
{
    printf("usage: lslam %s %s\n\noptions:\n", cmd, usage);
    for (size_t i = 0; i < n; i++) {
        char left[64];
        snprintf(left, sizeof(left), "--%s%s", spec[i].name, spec[i].has_arg ? " X" : "");
        printf("  %-24s %s\n", left, spec[i].help);
    }
    printf("  %-24s %s\n", "--help", "this text");
}

int cli_parse(int argc, char **argv, const char *cmd, const char *usage, const cli_opt_t *spec, size_t n,
              cli_vals_t *out)
{
    memset(out, 0, sizeof(*out));
    if (n > CLI_MAX_OPTS) { /* a command's table past the parser's room: a build error in effect */
        fprintf(stderr, "lslam %s: %zu options, more than the parser holds (CLI_MAX_OPTS %d in tools/cli.h)\n", cmd,
                n, CLI_MAX_OPTS);
        return -1;
    }
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            print_help(cmd, usage, spec, n);
            return 1;
        }
        if (strncmp(a, "--", 2) != 0) {
            if (out->n_pos >= 8) {
                fprintf(stderr, "lslam %s: too many arguments\n", cmd);
                return -1;
            }
            out->pos[out->n_pos++] = a;
            continue;
        }
        const char *name = a + 2;
        const char *eq = strchr(name, '=');
        size_t len = eq ? (size_t)(eq - name) : strlen(name);
        size_t k = 0;
        while (k < n && !(strlen(spec[k].name) == len && strncmp(spec[k].name, name, len) == 0)) {
            k++;
        }
        if (k == n) {
            fprintf(stderr, "lslam %s: unknown option '%s' (see lslam %s --help)\n", cmd, a, cmd);
            return -1;
        }
        out->set[k] = 1;
        if (spec[k].has_arg) {
            if (eq) {
                out->val[k] = eq + 1;
            } else if (i + 1 < argc) {
                out->val[k] = argv[++i];
            } else {
                fprintf(stderr, "lslam %s: option --%s needs a value\n", cmd, spec[k].name);
                return -1;
            }
        } else if (eq) {
            fprintf(stderr, "lslam %s: option --%s takes no value\n", cmd, spec[k].name);
            return -1;
        }
    }
    return 0;
}

int cli_no_positional(const char *cmd, const cli_vals_t *v)
{
    if (v->n_pos > 0) {
        fprintf(stderr, "lslam %s: unexpected argument '%s' (see lslam %s --help)\n", cmd, v->pos[0], cmd);
        return -1;
    }
    return 0;
}

static size_t find(const cli_opt_t *spec, size_t n, const char *name)
{
    for (size_t k = 0; k < n; k++) {
        if (strcmp(spec[k].name, name) == 0) {
            return k;
        }
    }
    return n;
}

const char *cli_get(const cli_vals_t *v, const cli_opt_t *spec, size_t n, const char *name)
{
    const size_t k = find(spec, n, name);
    return k < n && v->set[k] ? v->val[k] : NULL;
}

int cli_has(const cli_vals_t *v, const cli_opt_t *spec, size_t n, const char *name)
{
    const size_t k = find(spec, n, name);
    return k < n && v->set[k];
}

int cli_u64(const char *cmd, const char *name, const char *s, uint64_t lo, uint64_t hi, uint64_t *out)
{
    char *end;
    errno = 0;
    if (s == NULL || *s == '-' || *s == '\0') {
        fprintf(stderr, "lslam %s: --%s: expected a non-negative integer, got '%s'\n", cmd, name, s ? s : "");
        return -1;
    }
    const unsigned long long v = strtoull(s, &end, 10);
    if (errno != 0 || *end != '\0' || v < lo || v > hi) {
        fprintf(stderr, "lslam %s: --%s: expected an integer in [%llu, %llu], got '%s'\n", cmd, name,
                (unsigned long long)lo, (unsigned long long)hi, s);
        return -1;
    }
    *out = v;
    return 0;
}

int cli_f64(const char *cmd, const char *name, const char *s, double lo, double hi, double *out)
{
    char *end;
    if (s == NULL || *s == '\0') {
        fprintf(stderr, "lslam %s: --%s: expected a number\n", cmd, name);
        return -1;
    }
    const double v = strtod(s, &end);
    if (*end != '\0' || !isfinite(v) || v < lo || v > hi) {
        fprintf(stderr, "lslam %s: --%s: expected a number in [%g, %g], got '%s'\n", cmd, name, lo, hi, s);
        return -1;
    }
    *out = v;
    return 0;
}

/* a comma-separated list, each item through one (u64 or f64) check */
static int parse_list(const char *cmd, const char *name, const char *s, double lo, double hi, uint64_t *u,
                      double *f, size_t cap, size_t *n)
{
    char buf[512];
    snprintf(buf, sizeof(buf), "%s", s);
    *n = 0;
    for (char *tok = strtok(buf, ","); tok != NULL; tok = strtok(NULL, ",")) {
        if (*n >= cap) {
            fprintf(stderr, "lslam %s: --%s: at most %zu values\n", cmd, name, cap);
            return -1;
        }
        const int bad = u != NULL ? cli_u64(cmd, name, tok, (uint64_t)lo, (uint64_t)hi, &u[*n])
                                  : cli_f64(cmd, name, tok, lo, hi, &f[*n]);
        if (bad != 0) {
            return -1;
        }
        (*n)++;
    }
    if (*n == 0) {
        fprintf(stderr, "lslam %s: --%s: empty list\n", cmd, name);
        return -1;
    }
    return 0;
}

int cli_u64_list(const char *cmd, const char *name, const char *s, uint64_t lo, uint64_t hi, uint64_t *out,
                 size_t cap, size_t *n)
{
    return parse_list(cmd, name, s, (double)lo, (double)hi, out, NULL, cap, n);
}

int cli_f64_list(const char *cmd, const char *name, const char *s, double lo, double hi, double *out, size_t cap,
                 size_t *n)
{
    return parse_list(cmd, name, s, lo, hi, NULL, out, cap, n);
}
