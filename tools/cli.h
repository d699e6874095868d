/* Command-line helpers of the lslam tool: --key value options with checked numbers. */
#ifndef LSLAM_TOOLS_CLI_H
#define LSLAM_TOOLS_CLI_H

#include <stddef.h>
#include <stdint.h>

#define CLI_MAX_OPTS 96 /* a command with more options is refused by cli_parse (it would overrun) */

typedef struct {
    const char *name; /* without the leading dashes */
    int has_arg;
    const char *help;
} cli_opt_t;

typedef struct {
    const char *val[CLI_MAX_OPTS];
    int set[CLI_MAX_OPTS];
    const char *pos[8];
    int n_pos;
} cli_vals_t;

/* returns 0 ok, 1 when --help was printed, -1 on a bad argument (message printed) */
int cli_parse(int argc, char **argv, const char *cmd, const char *usage, const cli_opt_t *spec, size_t n,
              cli_vals_t *out);
/* -1 with "lslam CMD: unexpected argument 'x'" when v holds positional arguments */
int cli_no_positional(const char *cmd, const cli_vals_t *v);
const char *cli_get(const cli_vals_t *v, const cli_opt_t *spec, size_t n, const char *name);
int cli_has(const cli_vals_t *v, const cli_opt_t *spec, size_t n, const char *name);
/* checked conversions: print "lslam CMD: --NAME: ..." and return -1 on error */
int cli_u64(const char *cmd, const char *name, const char *s, uint64_t lo, uint64_t hi, uint64_t *out);
int cli_f64(const char *cmd, const char *name, const char *s, double lo, double hi, double *out);
/* comma-separated list of unsigned integers */
int cli_u64_list(const char *cmd, const char *name, const char *s, uint64_t lo, uint64_t hi, uint64_t *out,
                 size_t cap, size_t *n);
/* comma-separated list of numbers, each in [lo, hi] */
int cli_f64_list(const char *cmd, const char *name, const char *s, double lo, double hi, double *out, size_t cap,
                 size_t *n);

#endif
