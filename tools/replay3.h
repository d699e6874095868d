/* The 6-DoF drive on the onboard path (docs/ports.md): `lslam convert` writes a 6-DoF drive (a
 * simulated scenario's log, Starry Night) as an LCM event log - the drive's settings (drive_t,
 * first), then each step's controls3_t and its scan (features3d_t or points3d_t) - and `lslam
 * replay --lcm` reads one back through the port layer's decoders, the 6-DoF pipeline and the
 * runner into the filter; the options of the 6-DoF filter are `lslam run`'s. Host side. */
#ifndef LSLAM_TOOLS_REPLAY3_H
#define LSLAM_TOOLS_REPLAY3_H

#include <stdint.h>
#include <stdio.h>

#include "cli.h"
#include "drive3.h"
#include "lslam/filter3.h"

#define LSLAM_CONTROLS3_CHANNEL "CONTROLS3"
#define LSLAM_FEATURES3D_CHANNEL "FEATURES3D"
#define LSLAM_POINTS3D_CHANNEL "POINTS3D"

/* the 6-DoF filter's options (--filter, --particles, --seed, --known-assoc, --proposal and the
 * 6-DoF tuning), as run and replay take them: checked before anything is built (a bad one said
 * on stderr: 2), then applied to the drive's parameters */
int drive3_check_options(const char *cmd, const char *what, const cli_vals_t *v, const cli_opt_t *spec, size_t n);
void drive3_apply_options(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, lslam3_params_t *prm,
                          uint64_t *seed);
/* the filter's name of --filter (checked) */
const char *drive3_filter_name(const cli_vals_t *v, const cli_opt_t *spec, size_t n);

/* the drive as an LCM event log at path (prm: the drive's parameters before any option); 0, or
 * -1 with err */
int convert3_lcm(const drive3_t *d, const lslam3_params_t *prm, const char *source, const char *path, char *err,
                 size_t errlen);

/* 1 when the LCM log at path begins with a 6-DoF drive's settings */
int replay3_is(const char *path);

/* why the LCM log at path alone cannot be replayed (not a 6-DoF drive): err says it; the exit
 * status (1: not a readable LCM log, 2: a planar log given without its CAN log) */
int replay3_not_6dof(const char *path, char *err, size_t errlen);

/* lslam replay --lcm F of a 6-DoF drive: its settings, the options, the trajectory after every
 * step (TUM) when asked; the exit status */
int replay3_cmd(const char *path, const cli_vals_t *v, const cli_opt_t *spec, size_t n);

#endif
