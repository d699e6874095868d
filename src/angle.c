/* Angle wrapping (the implementation is wrap_pi in mat.h, inlined where the core uses it). */
#include "lslam/model.h"

#include "mat.h"

float lslam_wrap(float a)
{
    return wrap_pi(a);
}
