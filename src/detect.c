/* Point-feature detectors for planar laser scans (detect.h). The tree detector follows
 * detectTreesI16 (J. Guivant, ACFR 1999) step by step; docs/detectors.md states the rules.
 * O(n) per scan, no allocation, scratch in the caller's lslam_detect_scratch_t. */
#include <math.h>
#include <string.h>

#include "lslam/detect.h"

#define PI_F 3.14159265358979f

lslam_scan_format_t lslam_scan_format_acfr(void)
{
    const lslam_scan_format_t f = {-0.5f * PI_F, PI_F / 360.0f, 0.01f, 13u, 360u};
    return f;
}

void lslam_tree_params_default(lslam_tree_params_t *p)
{
    if (p == NULL) {
        return;
    }
    p->max_range_m = 75.0f;
    p->min_range_m = 1.0f;
    p->jump_m = 1.5f;
    p->gap_rad = 10.0f * PI_F / 360.0f;
    p->occlusion_m = 3.0f;
    p->occlusion_span = 3u;
    p->near_angle_rad = 2.0f * PI_F / 360.0f;
    p->max_size_m = 1.0f;
    p->edge_rad = 5.0f * PI_F / 306.0f; /* sic: detectTreesI16's value (2.94 deg) */
    p->compact_frac = 1.0f / 3.0f;
    p->reference_rounding = 1u;
}

/* detectTreesI16's angle of beam k, AA = [0:360] * pi / 360 evaluated in IEEE double as
 * (k * pi) / 360; with its thresholds 10 * pi / 360 and 2 * pi / 360 evaluated the same way.
 * Differences of exactly 2 or 10 beams fall on either side of those thresholds depending on k
 * (158 of 359 and 175 of 351 are "below"): reproducing them needs the same arithmetic. Double is
 * used for these two comparisons only (a few per scan; software double on a Cortex-M4F). */
#if LSLAM_DETECT_REFERENCE
#define REF_PI 3.141592653589793
static int ref_gap_above(uint16_t bpp, uint16_t k0, uint16_t k1, double thr_times_pi)
{
    const double a0 = ((double)k0 * REF_PI) / (double)bpp;
    const double a1 = ((double)k1 * REF_PI) / (double)bpp;
    return a1 - a0 > (thr_times_pi * REF_PI) / 360.0;
}

/* "below the 1 deg threshold" in the reference form: a1 - a0 < thr */
static int ref_near(uint16_t bpp, uint16_t k0, uint16_t k1)
{
    return ((double)k1 * REF_PI) / (double)bpp - ((double)k0 * REF_PI) / (double)bpp < (2.0 * REF_PI) / 360.0;
}
#endif

void lslam_reflector_params_default(lslam_reflector_params_t *p)
{
    if (p == NULL) {
        return;
    }
    p->min_range_m = 1.0f;
    p->max_range_m = 30.0f;
    p->min_intensity = 1u;
    p->max_beams = 20u;
}

static int format_ok(const lslam_scan_format_t *f)
{
    return isfinite(f->first_bearing_rad) && f->step_rad > 0.0f && f->step_rad < PI_F && f->range_scale_m > 0.0f &&
           isfinite(f->range_scale_m) && f->range_bits >= 1u && f->range_bits <= 16u;
}

static void emit(lslam_feature_t *out, uint16_t max_out, uint16_t *n_out, lslam_detect_report_t *rep, float r, float b,
                 float size)
{
    if (*n_out < max_out) {
        out[*n_out].range_m = r;
        out[*n_out].bearing_rad = b;
        out[*n_out].size_m = size;
        (*n_out)++;
        rep->found++;
    } else {
        rep->dropped++;
    }
}

lslam_status_t lslam_detect_trees(const lslam_scan_format_t *fmt, const lslam_tree_params_t *prm,
                                  const uint16_t *raw, uint16_t n, lslam_detect_scratch_t *ws,
                                  lslam_feature_t *out, uint16_t max_out, uint16_t *n_out,
                                  lslam_detect_report_t *report)
{
    lslam_detect_report_t rep_local = {0, 0, 0, 0, 0, 0, 0};
    lslam_detect_report_t *rep = report != NULL ? report : &rep_local;
    if (fmt == NULL || prm == NULL || raw == NULL || ws == NULL || n_out == NULL || (out == NULL && max_out > 0u) ||
        n < 2u || n > LSLAM_MAX_BEAMS || !format_ok(fmt) || !(prm->max_range_m > prm->min_range_m) ||
        !(prm->jump_m > 0.0f) || !(prm->gap_rad > 0.0f) || !(prm->max_size_m > 0.0f) ||
        !(prm->occlusion_m >= 0.0f) || !(prm->near_angle_rad >= 0.0f) || !(prm->edge_rad >= 0.0f) ||
        !(prm->compact_frac > 0.0f)) {
        return LSLAM_ERR_ARG;
    }
    memset(rep, 0, sizeof(*rep));
    *n_out = 0u;
    const uint16_t mask = (uint16_t)(fmt->range_bits >= 16u ? 0xFFFFu : ((1u << fmt->range_bits) - 1u));
    const float step = fmt->step_rad;

    /* 1. beams in range (angles are measured from beam 0: a = k * step) */
    uint16_t L1 = 0u;
    for (uint16_t k = 0; k < n; k++) {
        const float r = (float)(raw[k] & mask) * fmt->range_scale_m;
        if (r < prm->max_range_m) {
            ws->r[L1] = r;
            ws->beam[L1] = k;
            L1++;
        }
    }
    if (L1 == 0u) {
        return LSLAM_OK;
    }

    /* 2. segments: split where the range jumps or the angle gap is large */
    uint16_t L2 = 0u;
    ws->s0[0] = 0u;
    /* the reference rounding needs double arithmetic: a build with LSLAM_DETECT_REFERENCE 0 (the
     * firmware configuration) uses the float thresholds whatever the parameter says */
#if LSLAM_DETECT_REFERENCE
    const int ref = prm->reference_rounding != 0u && fmt->beams_per_pi != 0u;
#endif
    for (uint16_t i = 0; i + 1u < L1; i++) {
        const float dr = fabsf(ws->r[i + 1u] - ws->r[i]);
#if LSLAM_DETECT_REFERENCE
        const int gap = ref ? ref_gap_above(fmt->beams_per_pi, ws->beam[i], ws->beam[i + 1u], 10.0)
                            : (float)(ws->beam[i + 1u] - ws->beam[i]) * step > prm->gap_rad;
#else
        const int gap = (float)(ws->beam[i + 1u] - ws->beam[i]) * step > prm->gap_rad;
#endif
        if (dr > prm->jump_m || gap) {
            ws->s1[L2] = i;
            L2++;
            ws->s0[L2] = (uint16_t)(i + 1u);
        }
    }
    ws->s1[L2] = (uint16_t)(L1 - 1u);
    L2++;
    rep->segments = L2;
    memset(ws->flag, 0, L2);

#define PX(i) (ws->r[i] * cosf((float)ws->beam[i] * step))
#define PY(i) (ws->r[i] * sinf((float)ws->beam[i] * step))
    /* 3. occlusion: the last point of segment j close to the first point of segment j + g, g <= span */
    const float occ2 = prm->occlusion_m * prm->occlusion_m;
    for (uint16_t g = 1u; g <= prm->occlusion_span; g++) {
        for (uint16_t j = 0; j + g < L2; j++) {
            const float dx = PX(ws->s0[j + g]) - PX(ws->s1[j]);
            const float dy = PY(ws->s0[j + g]) - PY(ws->s1[j]);
            if (dx * dx + dy * dy < occ2) {
                ws->flag[j] = 1u;
                ws->flag[j + g] = 1u;
            }
        }
    }
    /* segments close in angle as seen from the sensor: the one behind is dropped */
    for (uint16_t j = 0; j + 1u < L2; j++) {
        const uint16_t k0 = ws->beam[ws->s1[j]];
        const uint16_t k1 = ws->beam[ws->s0[j + 1u]];
        /* "below the threshold" = not above and not equal: in the reference form a1 - a0 < thr */
#if LSLAM_DETECT_REFERENCE
        const int near = ref ? ref_near(fmt->beams_per_pi, k0, k1) : (float)(k1 - k0) * step < prm->near_angle_rad;
#else
        const int near = (float)(k1 - k0) * step < prm->near_angle_rad;
#endif
        if (near) {
            const int back_is_next = ws->r[ws->s0[j + 1u]] > ws->r[ws->s1[j]];
            ws->flag[back_is_next ? j + 1u : j] = 1u;
        }
    }

    /* 4. per surviving segment: size, range, edges, compactness, then the trunk */
    const float total = (float)(n - 1u) * step;
    for (uint16_t j = 0; j < L2; j++) {
        if (ws->flag[j]) {
            rep->occluded++;
            continue;
        }
        const uint16_t i0 = ws->s0[j];
        const uint16_t i1 = ws->s1[j];
        const float dx = PX(i0) - PX(i1);
        const float dy = PY(i0) - PY(i1);
        if (!(dx * dx + dy * dy < prm->max_size_m * prm->max_size_m)) {
            rep->too_large++;
            continue;
        }
        const float a0 = (float)ws->beam[i0] * step;
        const float a1 = (float)ws->beam[i1] * step;
        const float r0 = ws->r[i0];
        const float r1 = ws->r[i1];
        if (!(r0 > prm->min_range_m && a0 > prm->edge_rad && a1 < total - prm->edge_rad)) {
            rep->near_edge++;
            continue;
        }
        const float width = (a1 + step - a0) * 0.5f * (r0 + r1); /* one beam wider than the span */
        if (!(fabsf(r0 - r1) < width * prm->compact_frac)) {
            rep->not_compact++;
            continue;
        }
        /* range: the middle point(s) of the segment plus the radius */
        const uint16_t ma = (uint16_t)((i0 + i1) / 2u);
        const uint16_t mb = (uint16_t)((i0 + i1 + 1u) / 2u);
        const float rs = 0.5f * (ws->r[ma] + ws->r[mb]);
        emit(out, max_out, n_out, rep, rs + 0.5f * width, fmt->first_bearing_rad + 0.5f * (a0 + a1), width);
    }
#undef PX
#undef PY
    return LSLAM_OK;
}

lslam_status_t lslam_detect_reflectors(const lslam_scan_format_t *fmt, const lslam_reflector_params_t *prm,
                                       const uint16_t *raw, uint16_t n, lslam_feature_t *out, uint16_t max_out,
                                       uint16_t *n_out, lslam_detect_report_t *report)
{
    lslam_detect_report_t rep_local = {0, 0, 0, 0, 0, 0, 0};
    lslam_detect_report_t *rep = report != NULL ? report : &rep_local;
    if (fmt == NULL || prm == NULL || raw == NULL || n_out == NULL || (out == NULL && max_out > 0u) || n < 2u ||
        n > LSLAM_MAX_BEAMS || !format_ok(fmt) || fmt->range_bits >= 16u || !(prm->max_range_m > prm->min_range_m) ||
        prm->min_intensity < 1u || prm->max_beams < 1u) {
        return LSLAM_ERR_ARG;
    }
    memset(rep, 0, sizeof(*rep));
    *n_out = 0u;
    const uint16_t mask = (uint16_t)((1u << fmt->range_bits) - 1u);
    uint16_t k = 0u;
    while (k < n) {
        uint16_t run = 0u;
        float rsum = 0.0f;
        uint32_t ksum = 0u;
        while (k < n) {
            const float r = (float)(raw[k] & mask) * fmt->range_scale_m;
            const unsigned level = (unsigned)raw[k] >> fmt->range_bits;
            if (!(level >= prm->min_intensity && r > prm->min_range_m && r < prm->max_range_m)) {
                break;
            }
            rsum += r;
            ksum += k;
            run++;
            k++;
        }
        if (run == 0u) {
            k++;
            continue;
        }
        rep->segments++;
        if (run > prm->max_beams) {
            rep->too_large++;
            continue;
        }
        const float kmean = (float)ksum / (float)run;
        const float rmean = rsum / (float)run;
        emit(out, max_out, n_out, rep, rmean, fmt->first_bearing_rad + kmean * fmt->step_rad,
             (float)run * fmt->step_rad * rmean);
    }
    return LSLAM_OK;
}
