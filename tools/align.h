/* Rigid 2-D alignment (rotation + translation, no scale) of point sets, by Eigen::umeyama
 * (tools/align.cpp). Host side only. */
#ifndef LSLAM_TOOLS_ALIGN_H
#define LSLAM_TOOLS_ALIGN_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* the R (row-major 2x2) and t minimising sum |R src_i + t - dst_i|^2; src, dst: n x {x, y}.
 * 0 on success, -1 for n < 2 or a degenerate set. */
int align_rigid_2d(const double *src, const double *dst, size_t n, double R[4], double t[2]);

#ifdef __cplusplus
}
#endif

#endif
