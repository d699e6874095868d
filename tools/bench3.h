/* lslam bench on the 6-DoF drives: the 3-D scenarios (3d-noloop, 3d-loop32, 3d-loop64; run r
 * simulated with noise seed seed + r) and Starry Night (one drive, filter seed seed + r); per
 * filter and particle count the position error against the truth (mean over runs, 95 %
 * interval), the error at the loop's closure, the rotation error, the resampling share and the
 * time per step, dead reckoning beside them, and paired ratios against lslam. */
#ifndef LSLAM_TOOLS_BENCH3_H
#define LSLAM_TOOLS_BENCH3_H

#include "cli.h"

/* 1 when the scenario is a 6-DoF drive bench3 runs */
int bench3_is(const char *scenario);
/* the bench with the parsed options of lslam bench; the exit code */
int bench3_main(const char *scenario, const cli_vals_t *v, const cli_opt_t *spec, size_t n);

#endif
