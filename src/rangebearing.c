/* The planar range-bearing sensor (paper eq. 2) and its linearisations. Pure, O(1). */
#include "lslam/model.h"

#include <math.h>
#include <stddef.h>

#include "mat.h"

void lslam_rb_to_rel(float d, float b, float phi, float sd, float sb, float z[2], float Q[3])
{
    const float al = phi + b;
    const float c = cosf(al);
    const float s = sinf(al);
    z[0] = d * c;
    z[1] = d * s;
    const float vd = sd * sd;
    const float vt = d * d * sb * sb;
    Q[0] = vd * c * c + vt * s * s;
    Q[1] = (vd - vt) * c * s;
    Q[2] = vd * s * s + vt * c * c;
}

lslam_status_t lslam_rb_predict(const float pose[3], float tx, float ty, float *d, float *b,
                                float Ht[4], float Hx[6])
{
    const float dx = tx - pose[0];
    const float dy = ty - pose[1];
    const float q = dx * dx + dy * dy;
    if (!(q > 1e-6f)) {
        return LSLAM_ERR_SINGULAR;
    }
    const float r = sqrtf(q);
    *d = r;
    *b = wrap_pi(atan2f(dy, dx) - pose[2]);
    if (Ht != NULL) {
        Ht[0] = dx / r;
        Ht[1] = dy / r;
        Ht[2] = -dy / q;
        Ht[3] = dx / q;
    }
    if (Hx != NULL) {
        Hx[0] = -dx / r;
        Hx[1] = -dy / r;
        Hx[2] = 0.0f;
        Hx[3] = dy / q;
        Hx[4] = -dx / q;
        Hx[5] = -1.0f;
    }
    return LSLAM_OK;
}
