/* Angle wrapping, shared by every model. */
#include "lslam/model.h"

#include <math.h>

#include "mat.h"

float lslam_wrap(float a)
{
    if (a > LSLAM_PI || a <= -LSLAM_PI) {
        a = fmodf(a + LSLAM_PI, LSLAM_TWO_PI);
        if (a <= 0.0f) {
            a += LSLAM_TWO_PI;
        }
        a -= LSLAM_PI;
    }
    return a;
}
