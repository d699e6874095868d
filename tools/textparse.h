/* Strict parsing for the text formats the tools read (the planar and 3-D logs): refusals that
 * name FILE:LINE, and number helpers that read one token at *s, advance *s past it and return 0,
 * or -1 leaving *s. */
#ifndef LSLAM_TOOLS_TEXTPARSE_H
#define LSLAM_TOOLS_TEXTPARSE_H

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

/* where a reader is: the file and line its refusals name */
typedef struct {
    const char *file;
    long line;
    char *err;
    size_t errlen;
} tp_ctx_t;

/* err = "FILE:LINE: what"; returns -1 */
static inline int tp_fail(tp_ctx_t *c, const char *what)
{
    snprintf(c->err, c->errlen, "%s:%ld: %s", c->file, c->line, what);
    return -1;
}

static inline int tp_i64(const char **s, int64_t *out)
{
    char *end;
    errno = 0;
    const long long v = strtoll(*s, &end, 10);
    if (end == *s || errno != 0) {
        return -1;
    }
    *out = (int64_t)v;
    *s = end;
    return 0;
}

/* a whole number in [0, UINT64_MAX] (a seed: the writers print it with PRIu64) */
static inline int tp_u64(const char **s, uint64_t *out)
{
    const char *p = *s;
    while (*p == ' ' || *p == '\t') {
        p++;
    }
    if (*p < '0' || *p > '9') { /* strtoull would take a sign and negate */
        return -1;
    }
    char *end;
    errno = 0;
    const unsigned long long v = strtoull(p, &end, 10);
    if (end == p || errno != 0) {
        return -1;
    }
    *out = (uint64_t)v;
    *s = end;
    return 0;
}

/* a number that is finite as the float the core receives (1e39 is finite in double only) */
static inline int tp_f64(const char **s, double *out)
{
    char *end;
    const double v = strtod(*s, &end);
    if (end == *s || !isfinite(v) || !isfinite((float)v)) {
        return -1;
    }
    *out = v;
    *s = end;
    return 0;
}

/* n such numbers in a row */
static inline int tp_f64s(const char **s, double *v, int n)
{
    for (int i = 0; i < n; i++) {
        if (tp_f64(s, &v[i]) != 0) {
            return -1;
        }
    }
    return 0;
}

/* 1 when only blanks remain */
static inline int tp_end(const char *s)
{
    while (*s == ' ' || *s == '\t' || *s == '\r' || *s == '\n') {
        s++;
    }
    return *s == '\0';
}

#endif
