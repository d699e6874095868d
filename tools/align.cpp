// Rigid 2-D alignment with Eigen::umeyama (host side only; Eigen never enters the core).
#include "align.h"

#include <Eigen/Geometry>

extern "C" int align_rigid_2d(const double *src, const double *dst, size_t n, double R[4], double t[2])
{
    if (src == nullptr || dst == nullptr || n < 2) {
        return -1;
    }
    Eigen::Matrix<double, 2, Eigen::Dynamic> a(2, n), b(2, n);
    for (size_t i = 0; i < n; i++) {
        a(0, i) = src[2 * i];
        a(1, i) = src[2 * i + 1];
        b(0, i) = dst[2 * i];
        b(1, i) = dst[2 * i + 1];
    }
    const Eigen::Matrix3d T = Eigen::umeyama(a, b, false);
    if (!T.allFinite()) {
        return -1;
    }
    R[0] = T(0, 0);
    R[1] = T(0, 1);
    R[2] = T(1, 0);
    R[3] = T(1, 1);
    t[0] = T(0, 2);
    t[1] = T(1, 2);
    return 0;
}
