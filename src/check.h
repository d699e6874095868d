/* The parameter checks of both filters (internal): a refused parameter named with its value and
 * range (lslam_param_error_t, include/lslam/types.h). */
#ifndef LSLAM_CHECK_H
#define LSLAM_CHECK_H

#include <stdint.h>

#include "lslam/types.h"

/* record why a parameter is refused; returns LSLAM_ERR_CONFIG */
static inline lslam_status_t lslam_refuse(lslam_param_error_t *e, const char *field, float v, float lo, float hi,
                                          uint8_t lo_open, uint8_t hi_open, const char *note)
{
    if (e != NULL) {
        e->field = field;
        e->value = v;
        e->min = lo;
        e->max = hi;
        e->min_open = lo_open;
        e->max_open = hi_open;
        e->note = note;
    }
    return LSLAM_ERR_CONFIG;
}

/* the start of every parameter check: nothing refused yet (e may be NULL); LSLAM_ERR_ARG for
 * params NULL, else LSLAM_OK */
static inline lslam_status_t lslam_check_start(const void *params, lslam_param_error_t *e)
{
    if (e != NULL) {
        e->field = NULL;
        e->note = NULL;
    }
    return params == NULL ? LSLAM_ERR_ARG : LSLAM_OK;
}

/* the kind a filter is asked for: one of lslam_filter_kind_t's, and built (built != 0; else the
 * note says why not) */
#define LSLAM_NEED_KIND(e, kind, built, note)                                                      \
    do {                                                                                          \
        LSLAM_NEED((e), "kind", (unsigned)(kind), 0.0f, (float)(LSLAM_FILTER_COUNT - 1), 0, 0);    \
        if (!(built)) {                                                                           \
            return lslam_refuse((e), "kind", (float)(kind), 0.0f, (float)(LSLAM_FILTER_COUNT - 1), \
                                0, 0, (note));                                                    \
        }                                                                                         \
    } while (0)

/* v in [lo, hi] (or (lo, hi], [lo, hi) with the open flags), else return the refusal from the
 * calling check (its lslam_param_error_t *e); NaN never is in. LSLAM_FLT_MAX as hi: any finite
 * value */
#define LSLAM_FLT_MAX 3.40282347e+38f
#define LSLAM_NEED(e, field, v, lo, hi, lo_open, hi_open)                                          \
    do {                                                                                          \
        const float v_ = (float)(v);                                                              \
        const int ok_lo_ = (lo_open) ? v_ > (lo) : v_ >= (lo);                                     \
        const int ok_hi_ = (hi_open) ? v_ < (hi) : v_ <= (hi);                                     \
        if (!(ok_lo_ && ok_hi_)) {                                                                \
            return lslam_refuse((e), (field), v_, (lo), (hi), (lo_open), (hi_open), NULL);        \
        }                                                                                         \
    } while (0)

#endif /* LSLAM_CHECK_H */
