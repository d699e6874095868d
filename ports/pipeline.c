/* The port layer's path from decoded input to the runner (pipeline.h). */
#include "pipeline.h"

#include <math.h>
#include <string.h>

void lslam_pipeline_init(lslam_pipeline_t *p, lslam_filter_t *f, lslam_runner_t *r, lslam_detector_t det,
                         float range_scale_m, uint8_t range_bits)
{
    memset(&p->cnt, 0, sizeof(p->cnt));
    p->f = f;
    p->runner = r;
    lslam_can_odom_init(&p->can, 0);
    p->detector = det;
    p->range_scale_m = range_scale_m;
    p->range_bits = range_bits;
    lslam_tree_params_default(&p->tree);
    lslam_reflector_params_default(&p->reflector);
    p->lcm_offset_us = 0;
    p->have_offset = 0u;
}

/* the laser's time on the arrival clock; 0 when it cannot be put there (a time so far from the
 * arrival clock that the difference overflows: a corrupt stamp) */
static int scan_time(lslam_pipeline_t *p, int64_t utime, int64_t arrival_us, int64_t *t)
{
    int64_t d;
    if (__builtin_sub_overflow(arrival_us, utime, &d)) {
        return 0;
    }
    const int64_t off = (!p->have_offset || d < p->lcm_offset_us) ? d : p->lcm_offset_us;
    if (__builtin_add_overflow(utime, off, t)) {
        return 0;
    }
    p->lcm_offset_us = off;
    p->have_offset = 1u;
    return 1;
}

int64_t lslam_pipeline_scan_time(const lslam_pipeline_t *p, int64_t utime)
{
    int64_t t;
    return __builtin_add_overflow(utime, p->lcm_offset_us, &t) ? INT64_MIN : t;
}

static lslam_status_t pushed(lslam_pipeline_t *p, lslam_status_t st)
{
    if (st != LSLAM_OK) {
        p->cnt.push_refused++;
    }
    return st;
}

lslam_status_t lslam_pipeline_can(lslam_pipeline_t *p, const lslam_can_frame_t *fr, int64_t t_us)
{
    lslam_can_sample_t s;
    const lslam_can_result_t r = lslam_can_odom_decode(&p->can, fr, t_us, &s);
    if (r == LSLAM_CAN_REFUSED) {
        p->cnt.can_refused++;
        return LSLAM_OK;
    }
    if (r == LSLAM_CAN_FOREIGN) {
        p->cnt.can_foreign++;
        return LSLAM_OK;
    }
    if (r != LSLAM_CAN_SAMPLE) {
        return LSLAM_OK;
    }
    return pushed(p, lslam_runner_push_odometry(p->runner, s.t_us, s.v_mps, s.steer_rad));
}

void lslam_pipeline_raw_words(const lslam_pipeline_t *p, const lslam_lidar_msg_t *m, uint16_t *raw)
{
    const uint32_t rmask = (1u << p->range_bits) - 1u;
    const uint32_t imask = (1u << (16u - p->range_bits)) - 1u;
    for (uint16_t i = 0; i < m->n; i++) {
        const float c = m->ranges[i] / p->range_scale_m;
        uint32_t w = rmask; /* no return */
        if (c >= 0.0f && c <= (float)rmask) {
            w = (uint32_t)lrintf(c);
        }
        if (m->n_int > 0u) {
            const float lev = m->intensities[i];
            const uint32_t l = (lev >= 0.0f && lev <= (float)imask) ? (uint32_t)lrintf(lev) : 0u;
            w |= l << p->range_bits;
        }
        raw[i] = (uint16_t)w;
    }
}

lslam_status_t lslam_pipeline_lidar(lslam_pipeline_t *p, const lslam_lidar_msg_t *m, int64_t arrival_us)
{
    int64_t t;
    if (!scan_time(p, m->utime, arrival_us, &t)) {
        p->cnt.bad_time++;
        return LSLAM_ERR_TIME;
    }
    lslam_pipeline_raw_words(p, m, p->raw);
    lslam_scan_format_t fmt;
    fmt.first_bearing_rad = m->rad0;
    fmt.step_rad = m->radstep;
    fmt.range_scale_m = p->range_scale_m;
    fmt.range_bits = p->range_bits;
    /* beams per 180 deg, when the step is pi / k (the tree detector's reference angle tests) */
    const float k = 3.14159265358979f / m->radstep;
    const float kr = roundf(k);
    fmt.beams_per_pi = (kr >= 1.0f && kr <= 8192.0f && fabsf(k - kr) < 1e-3f) ? (uint16_t)kr : 0u;
    uint16_t nf = 0;
    lslam_detect_report_t rep;
    const lslam_status_t st =
        p->detector == LSLAM_DETECTOR_REFLECTORS
            ? lslam_detect_reflectors(&fmt, &p->reflector, p->raw, m->n, p->feat, LSLAM_MAX_OBS, &nf, &rep)
            : lslam_detect_trees(&fmt, &p->tree, p->raw, m->n, &p->ws, p->feat, LSLAM_MAX_OBS, &nf, &rep);
    if (st != LSLAM_OK) {
        p->cnt.bad_scans++;
        return st;
    }
    p->cnt.lidar_scans++;
    p->cnt.obs_dropped += rep.dropped;
    for (uint16_t q = 0; q < nf; q++) {
        p->obs[q].range_m = p->feat[q].range_m;
        p->obs[q].bearing_rad = p->feat[q].bearing_rad;
        p->obs[q].id = LSLAM_ID_UNKNOWN;
    }
    return pushed(p, lslam_runner_push_scan(p->runner, t, p->obs, nf));
}

lslam_status_t lslam_pipeline_features(lslam_pipeline_t *p, const lslam_features_msg_t *m, int64_t arrival_us)
{
    int64_t t;
    if (!scan_time(p, m->utime, arrival_us, &t)) {
        p->cnt.bad_time++;
        return LSLAM_ERR_TIME;
    }
    uint16_t n = m->n;
    if (n > LSLAM_MAX_OBS) {
        p->cnt.obs_dropped += (uint32_t)(n - LSLAM_MAX_OBS);
        n = LSLAM_MAX_OBS;
    }
    for (uint16_t q = 0; q < n; q++) {
        p->obs[q].range_m = m->range[q];
        p->obs[q].bearing_rad = m->bearing[q];
        p->obs[q].id = LSLAM_ID_UNKNOWN;
    }
    p->cnt.feature_scans++;
    return pushed(p, lslam_runner_push_scan(p->runner, t, p->obs, n));
}

/* ---- the 6-DoF path ------------------------------------------------------------------------ */

void lslam3_pipeline_init(lslam3_pipeline_t *p, lslam3_runner_t *r)
{
    memset(&p->cnt, 0, sizeof(p->cnt));
    p->runner = r;
    p->motion = r->f->prm.motion;
    p->offset_us = INT64_MAX;
}

void lslam3_pipeline_arrival(lslam3_pipeline_t *p, int64_t utime, int64_t arrival_us)
{
    const int64_t d = arrival_us - utime;
    if (d < p->offset_us) {
        p->offset_us = d;
    }
}

void lslam3_pipeline_set_time(lslam3_pipeline_t *p, int64_t arrival_us)
{
    if (p->offset_us != INT64_MAX) {
        lslam3_runner_set_time(p->runner, arrival_us - p->offset_us);
    }
}

int64_t lslam3_pipeline_next_due(const lslam3_pipeline_t *p)
{
    const int64_t due = lslam3_runner_next_due(p->runner);
    return due == INT64_MAX || p->offset_us == INT64_MAX ? INT64_MAX : due + p->offset_us;
}

static lslam_status_t pushed3(lslam3_pipeline_t *p, lslam_status_t st)
{
    if (st != LSLAM_OK) {
        p->cnt.push_refused++;
    }
    return st;
}

lslam_status_t lslam3_pipeline_controls(lslam3_pipeline_t *p, const lslam_controls3_msg_t *m)
{
    float u[6];
    if (p->motion == LSLAM3_MOTION_AIRPLANE) {
        const int fits = fabsf(m->velocity[1]) <= 0.0f && fabsf(m->velocity[2]) <= 0.0f && fabsf(m->rates[2]) <= 0.0f;
        if (!fits || (m->aided != 0 && m->aided != 1)) {
            p->cnt.bad_controls++;
            return LSLAM_ERR_ARG;
        }
        const float ua[6] = {m->velocity[0], m->rates[0], m->rates[1], 0.0f, 0.0f, 0.0f};
        memcpy(u, ua, sizeof(u));
    } else {
        if (m->aided != 0 && m->aided != 1) {
            p->cnt.bad_controls++;
            return LSLAM_ERR_ARG;
        }
        memcpy(u, m->velocity, 3 * sizeof(float));
        memcpy(&u[3], m->rates, 3 * sizeof(float));
    }
    p->cnt.controls++;
    return pushed3(p, m->aided ? lslam3_runner_push_control_aided(p->runner, m->utime, u, m->rotation)
                               : lslam3_runner_push_control(p->runner, m->utime, u));
}

static uint16_t scan_size(lslam3_pipeline_t *p, uint16_t n)
{
    if (n > LSLAM3_MAX_OBS) {
        p->cnt.obs_dropped += (uint32_t)(n - LSLAM3_MAX_OBS);
        return LSLAM3_MAX_OBS;
    }
    return n;
}

lslam_status_t lslam3_pipeline_features3d(lslam3_pipeline_t *p, const lslam_features3d_msg_t *m)
{
    const uint16_t n = scan_size(p, m->n);
    for (uint16_t q = 0; q < n; q++) {
        p->sph[q].range_m = m->range[q];
        p->sph[q].az_rad = m->azimuth[q];
        p->sph[q].el_rad = m->elevation[q];
        p->sph[q].id = m->id[q] < 0 ? LSLAM_ID_UNKNOWN : (uint32_t)m->id[q];
    }
    p->cnt.feature_scans++;
    return pushed3(p, lslam3_runner_push_scan(p->runner, m->utime, p->sph, n));
}

lslam_status_t lslam3_pipeline_points3d(lslam3_pipeline_t *p, const lslam_points3d_msg_t *m)
{
    const uint16_t n = scan_size(p, m->n);
    for (uint16_t q = 0; q < n; q++) {
        memcpy(p->pts[q].z, m->position[q], sizeof(p->pts[q].z));
        memcpy(p->pts[q].Q, m->covariance[q], sizeof(p->pts[q].Q));
        p->pts[q].id = m->id[q] < 0 ? LSLAM_ID_UNKNOWN : (uint32_t)m->id[q];
    }
    p->cnt.point_scans++;
    return pushed3(p, lslam3_runner_push_points(p->runner, m->utime, p->pts, n));
}
