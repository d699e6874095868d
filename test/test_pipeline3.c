/* The 6-DoF onboard path (ports/lcm/lcm_msgs.c, ports/pipeline.c over the 6-DoF runner): a
 * simulated 6-DoF drive (3d-loop32, the airplane; spherical scans with ids) and the same drive
 * as body-frame points with a rigid body's controls, each message encoded by lcm-gen's code,
 * decoded by the fixed-memory decoders, pushed through the pipeline into the runner with no
 * window, leave the filter byte for byte as the direct loop of lslam3_control / lslam3_observe
 * does; a packet cut short, with bytes after it, of another type or with too many features is
 * refused with its cause; controls the filter's model has no place for are refused and counted. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "lslam_msg_controls3_t.h"
#include "lslam_msg_features3d_t.h"
#include "lslam_msg_points3d_t.h"
#include "lslam/model3.h"
#include "pipeline.h"
#include "sim3.h"

static unsigned char g_buf[1 << 16];

static int enc_controls(int64_t t, const float vel[3], const float rates[3])
{
    lslam_msg_controls3_t m;
    memset(&m, 0, sizeof(m));
    m.utime = t;
    memcpy(m.velocity, vel, sizeof(m.velocity));
    memcpy(m.rates, rates, sizeof(m.rates));
    const int n = lslam_msg_controls3_t_encode(g_buf, 0, (int)sizeof(g_buf), &m);
    assert_true(n > 0);
    return n;
}

static int enc_features(int64_t t, const lslam3_obs_t *o, int32_t n)
{
    float r[64], a[64], e[64];
    int32_t id[64];
    for (int32_t k = 0; k < n; k++) {
        r[k] = o[k].range_m;
        a[k] = o[k].az_rad;
        e[k] = o[k].el_rad;
        id[k] = o[k].id == LSLAM_ID_UNKNOWN ? -1 : (int32_t)o[k].id;
    }
    lslam_msg_features3d_t m = {t, n, r, a, e, id};
    const int len = lslam_msg_features3d_t_encode(g_buf, 0, (int)sizeof(g_buf), &m);
    assert_true(len > 0);
    return len;
}

static int enc_points(int64_t t, const lslam3_point_t *pt, int32_t n)
{
    float pos[64][3], cov[64][6];
    float *pp[64], *cp[64];
    int32_t id[64];
    for (int32_t k = 0; k < n; k++) {
        memcpy(pos[k], pt[k].z, sizeof(pos[k]));
        memcpy(cov[k], pt[k].Q, sizeof(cov[k]));
        pp[k] = pos[k];
        cp[k] = cov[k];
        id[k] = pt[k].id == LSLAM_ID_UNKNOWN ? -1 : (int32_t)pt[k].id;
    }
    lslam_msg_points3d_t m = {t, n, pp, cp, id};
    const int len = lslam_msg_points3d_t_encode(g_buf, 0, (int)sizeof(g_buf), &m);
    assert_true(len > 0);
    return len;
}

static void a_drive_over_lcm_is_the_direct_loop(void **state)
{
    (void)state;
    drive3_t d;
    sim3_config_t cfg;
    sim3_info_t info;
    char err[256];
    assert_int_equal(sim3_make("3d-loop32", 3, &d, &cfg, &info, err, sizeof(err)), 0);
    const size_t steps = d.n < 400 ? d.n : 400;
    for (int points = 0; points <= 1; points++) {
        lslam3_params_t prm;
        sim3_params(&cfg, &prm);
        prm.n_particles = 6;
        prm.known_association = (uint8_t)points; /* the ids too, in one of the two */
        if (points) {
            prm.motion = LSLAM3_MOTION_RIGID;
            prm.sigma_v_mps[1] = prm.sigma_v_mps[2] = prm.sigma_v_mps[0];
            prm.sigma_w_rps[2] = prm.sigma_w_rps[0];
        }
        float p0[3], R0[9];
        for (int i = 0; i < 3; i++) p0[i] = (float)d.p[0][i];
        for (int i = 0; i < 9; i++) R0[i] = (float)d.R[0][i];
        lslam3_filter_t *a = calloc(1, sizeof(*a)), *b = calloc(1, sizeof(*b));
        lslam3_runner_t *r = calloc(1, sizeof(*r));
        lslam3_pipeline_t *pl = calloc(1, sizeof(*pl));
        lslam_controls3_msg_t *cm = calloc(1, sizeof(*cm));
        lslam_features3d_msg_t *fm = calloc(1, sizeof(*fm));
        lslam_points3d_msg_t *pm = calloc(1, sizeof(*pm));
        assert_int_equal(lslam3_init(a, &prm, p0, R0, 5), LSLAM_OK);
        assert_int_equal(lslam3_init(b, &prm, p0, R0, 5), LSLAM_OK);
        assert_int_equal(lslam3_runner_init(r, b, 0), LSLAM_OK);
        lslam3_pipeline_init(pl, r);
        lslam3_point_t pts[64];
        for (size_t k = 0; k < steps; k++) {
            const int64_t t = d.t_us[k];
            /* the drive's controls as the vehicle would send them */
            float u[6], vel[3], rates[3];
            memcpy(u, d.u[k], sizeof(u));
            if (points) { /* a rigid body: the airplane's controls in six values */
                const float ur[6] = {u[0], 0.0f, 0.0f, u[1], u[2], 0.0f};
                memcpy(u, ur, sizeof(u));
                memcpy(vel, ur, sizeof(vel));
                memcpy(rates, &ur[3], sizeof(rates));
            } else {
                const float va[3] = {u[0], 0.0f, 0.0f}, wa[3] = {u[1], u[2], 0.0f};
                memcpy(vel, va, sizeof(vel));
                memcpy(rates, wa, sizeof(rates));
            }
            assert_int_equal(lslam3_control(a, t, u), LSLAM_OK);
            int len = enc_controls(t, vel, rates);
            assert_int_equal(lslam_lcm_decode_controls3(g_buf, (size_t)len, cm), LSLAM_LCM_OK);
            assert_int_equal(lslam3_pipeline_controls(pl, cm), LSLAM_OK);
            const uint16_t n = d.count[k];
            if (n > 0) {
                const lslam3_obs_t *o = &d.sph[d.first[k]];
                if (points) {
                    for (uint16_t q = 0; q < n; q++) {
                        lslam_sph_to_body(o[q].range_m, o[q].az_rad, o[q].el_rad, prm.sigma_range_m, prm.sigma_az_rad,
                                          prm.sigma_el_rad, pts[q].z, pts[q].Q);
                        pts[q].id = o[q].id;
                    }
                    assert_int_equal(lslam3_observe_points(a, t, pts, n, NULL), LSLAM_OK);
                    len = enc_points(t, pts, n);
                    assert_int_equal(lslam_lcm_decode_points3d(g_buf, (size_t)len, pm), LSLAM_LCM_OK);
                    assert_int_equal(lslam3_pipeline_points3d(pl, pm), LSLAM_OK);
                } else {
                    assert_int_equal(lslam3_observe(a, t, o, n, NULL), LSLAM_OK);
                    len = enc_features(t, o, n);
                    assert_int_equal(lslam_lcm_decode_features3d(g_buf, (size_t)len, fm), LSLAM_LCM_OK);
                    assert_int_equal(lslam3_pipeline_features3d(pl, fm), LSLAM_OK);
                }
            }
            lslam_runner_event_t ev;
            while (lslam3_runner_next(r, &ev) == 1) assert_int_equal(ev.status, LSLAM_OK);
        }
        lslam_runner_event_t ev;
        while (lslam3_runner_drain(r, &ev) == 1) assert_int_equal(ev.status, LSLAM_OK);
        print_message("  %s: %zu steps, %u scans, %u landmarks; the pipeline's controls %u, scans %u, refused %u\n",
                      points ? "points, rigid body, known ids" : "range-azimuth-elevation, airplane", steps,
                      lslam3_counters(b)->scans, lslam3_landmark_count(b, 0), pl->cnt.controls,
                      pl->cnt.feature_scans + pl->cnt.point_scans, pl->cnt.push_refused + pl->cnt.bad_controls);
        assert_true(lslam3_counters(a)->scans > 50 && lslam3_counters(a)->updates > 100);
        assert_int_equal(pl->cnt.push_refused + pl->cnt.bad_controls + pl->cnt.obs_dropped, 0);
        assert_memory_equal(a, b, sizeof(*a));
        free(a);
        free(b);
        free(r);
        free(pl);
        free(cm);
        free(fm);
        free(pm);
    }
    drive3_free(&d);
}

static void bad_packets_and_controls_are_refused(void **state)
{
    (void)state;
    lslam_controls3_msg_t cm;
    lslam_features3d_msg_t *fm = calloc(1, sizeof(*fm));
    lslam_points3d_msg_t *pm = calloc(1, sizeof(*pm));
    const float vel[3] = {1.0f, 0.0f, 0.0f}, rates[3] = {0.1f, 0.2f, 0.0f};
    int len = enc_controls(100, vel, rates);
    assert_int_equal(lslam_lcm_decode_controls3(g_buf, (size_t)len, &cm), LSLAM_LCM_OK);
    assert_int_equal(cm.utime, 100);
    for (int cut = 0; cut < len; cut++) assert_int_equal(lslam_lcm_decode_controls3(g_buf, (size_t)cut, &cm), cut < 8 ? LSLAM_LCM_SHORT : LSLAM_LCM_SHORT);
    assert_int_equal(lslam_lcm_decode_controls3(g_buf, (size_t)len + 1u, &cm), LSLAM_LCM_TRAILING);
    assert_int_equal(lslam_lcm_decode_features3d(g_buf, (size_t)len, fm), LSLAM_LCM_TYPE);
    lslam3_obs_t o[3] = {{2.0f, 0.1f, 0.0f, 7u}, {3.0f, -0.1f, 0.2f, LSLAM_ID_UNKNOWN}, {4.0f, 0.3f, -0.2f, 9u}};
    len = enc_features(200, o, 3);
    assert_int_equal(lslam_lcm_decode_features3d(g_buf, (size_t)len, fm), LSLAM_LCM_OK);
    assert_int_equal(fm->n, 3);
    assert_int_equal(fm->id[0], 7);
    assert_int_equal(fm->id[1], -1);
    assert_true(fm->elevation[2] == -0.2f);
    assert_int_equal(lslam_lcm_decode_features3d(g_buf, (size_t)len - 1u, fm), LSLAM_LCM_SHORT);
    assert_int_equal(lslam_lcm_decode_points3d(g_buf, (size_t)len, pm), LSLAM_LCM_TYPE);
    lslam3_point_t pt[2] = {{{1, 2, 3}, {0.01f, 0, 0, 0.02f, 0, 0.03f}, 4u}, {{-1, 0.5f, 2}, {0.04f, 0.001f, 0, 0.05f, 0, 0.06f}, LSLAM_ID_UNKNOWN}};
    len = enc_points(300, pt, 2);
    assert_int_equal(lslam_lcm_decode_points3d(g_buf, (size_t)len, pm), LSLAM_LCM_OK);
    assert_int_equal(pm->n, 2);
    assert_true(pm->position[1][1] == 0.5f && pm->covariance[1][1] == 0.001f && pm->covariance[0][5] == 0.03f);
    assert_int_equal(pm->id[0], 4);
    assert_int_equal(pm->id[1], -1);
    assert_int_equal(lslam_lcm_decode_points3d(g_buf, (size_t)len + 3u, pm), LSLAM_LCM_TRAILING);
    /* a count beyond the decoder's buffer, and a negative one */
    len = enc_features(400, o, 1);
    const int32_t big = LSLAM_LCM_MAX_FEATURES + 1, neg = -1;
    for (int v = 0; v < 2; v++) {
        const int32_t c = v ? neg : big;
        unsigned char *np = &g_buf[16]; /* after the fingerprint and utime: the count, big-endian */
        np[0] = (unsigned char)((uint32_t)c >> 24);
        np[1] = (unsigned char)((uint32_t)c >> 16);
        np[2] = (unsigned char)((uint32_t)c >> 8);
        np[3] = (unsigned char)(uint32_t)c;
        assert_int_equal(lslam_lcm_decode_features3d(g_buf, (size_t)len, fm), LSLAM_LCM_TOO_MANY);
    }
    /* controls the model has no place for */
    lslam3_filter_t *f = calloc(1, sizeof(*f));
    lslam3_runner_t *r = calloc(1, sizeof(*r));
    lslam3_params_t prm;
    lslam3_params_default(&prm); /* the airplane */
    const float p0[3] = {0, 0, 0}, R0[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    assert_int_equal(lslam3_init(f, &prm, p0, R0, 1), LSLAM_OK);
    assert_int_equal(lslam3_runner_init(r, f, 0), LSLAM_OK);
    lslam3_pipeline_t pl;
    lslam3_pipeline_init(&pl, r);
    memset(&cm, 0, sizeof(cm));
    cm.velocity[0] = 1.0f;
    cm.rates[0] = 0.1f;
    assert_int_equal(lslam3_pipeline_controls(&pl, &cm), LSLAM_OK);
    cm.utime = 10;
    cm.velocity[1] = 0.2f; /* a lateral velocity: not the airplane's */
    assert_int_equal(lslam3_pipeline_controls(&pl, &cm), LSLAM_ERR_ARG);
    cm.velocity[1] = 0.0f;
    cm.rates[2] = NAN;
    assert_int_equal(lslam3_pipeline_controls(&pl, &cm), LSLAM_ERR_ARG);
    cm.rates[2] = 0.0f;
    cm.aided = 2;
    assert_int_equal(lslam3_pipeline_controls(&pl, &cm), LSLAM_ERR_ARG);
    assert_int_equal(pl.cnt.bad_controls, 3);
    /* the ids: -1 is unknown, the others the sensor's */
    assert_int_equal(lslam3_pipeline_points3d(&pl, pm), LSLAM_OK);
    assert_int_equal(pl.pts[0].id, 4u);
    assert_int_equal(pl.pts[1].id, LSLAM_ID_UNKNOWN);
    assert_true(pl.pts[1].z[2] == 2.0f && pl.pts[1].Q[1] == 0.001f);
    assert_int_equal(pl.cnt.controls, 1);
    assert_int_equal(lslam3_runner_pending(r) + lslam3_runner_counters(r)->odometry_fed +
                         lslam3_runner_counters(r)->scans_fed, 2);
    free(f);
    free(r);
    free(fm);
    free(pm);
}

/* the receiver's clock against the vehicle's: the offset the smallest arrival - utime seen (the
 * latency's least), the runner's window kept on the vehicle's clock - a scan at utime t held until
 * the receiver's clock reaches t + window + offset, not before; the due time said on the
 * receiver's clock */
static void the_runner_keeps_the_vehicles_clock(void **state)
{
    (void)state;
    lslam3_filter_t *f = calloc(1, sizeof(*f));
    lslam3_runner_t *r = calloc(1, sizeof(*r));
    lslam3_pipeline_t *p = calloc(1, sizeof(*p));
    lslam3_params_t prm;
    lslam3_params_default(&prm);
    prm.n_particles = 2;
    const float p0[3] = {0, 0, 0}, R0[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    assert_int_equal(lslam3_init(f, &prm, p0, R0, 1), LSLAM_OK);
    const int64_t window = 50000, base = 7000000000; /* the receiver's clock: 7000 s ahead */
    assert_int_equal(lslam3_runner_init(r, f, window), LSLAM_OK);
    lslam3_pipeline_init(p, r);
    assert_true(lslam3_pipeline_next_due(p) == INT64_MAX); /* no message yet */
    lslam3_pipeline_set_time(p, base); /* nothing before the first message */
    /* controls at 0 and 100 ms arriving 3 ms and 2 ms late, a scan at 100 ms 9 ms late */
    lslam_controls3_msg_t c;
    memset(&c, 0, sizeof(c));
    c.velocity[0] = 1.0f;
    c.utime = 0;
    assert_int_equal(lslam3_pipeline_controls(p, &c), LSLAM_OK);
    lslam3_pipeline_arrival(p, 0, base + 3000);
    c.utime = 100000;
    assert_int_equal(lslam3_pipeline_controls(p, &c), LSLAM_OK);
    lslam3_pipeline_arrival(p, 100000, base + 102000);
    lslam_features3d_msg_t fm;
    memset(&fm, 0, sizeof(fm));
    fm.utime = 100000;
    fm.n = 1;
    fm.range[0] = 3.0f;
    fm.id[0] = -1;
    assert_int_equal(lslam3_pipeline_features3d(p, &fm), LSLAM_OK);
    assert_int_equal(p->sph[0].id, LSLAM_ID_UNKNOWN); /* -1: unknown */
    lslam3_pipeline_arrival(p, 100000, base + 109000);
    assert_true(p->offset_us == base + 2000); /* the least latency: 2 ms */
    /* the first control was due at 50 ms (a newer sample came): fed; the rest held until the
     * receiver's clock passes 100 ms + window + offset */
    lslam_runner_event_t ev;
    lslam3_pipeline_set_time(p, base + 109000);
    int fed = 0;
    while (lslam3_runner_next(r, &ev) == 1) fed++;
    assert_int_equal(fed, 1);
    assert_true(lslam3_pipeline_next_due(p) == base + 2000 + 100000 + window);
    lslam3_pipeline_set_time(p, base + 2000 + 100000 + window - 1);
    assert_int_equal(lslam3_runner_next(r, &ev), 0);
    lslam3_pipeline_set_time(p, base + 2000 + 100000 + window);
    assert_int_equal(lslam3_runner_next(r, &ev), 1);
    assert_int_equal(ev.kind, LSLAM_SAMPLE_ODOMETRY);
    assert_int_equal(lslam3_runner_next(r, &ev), 1);
    assert_int_equal(ev.kind, LSLAM_SAMPLE_SCAN);
    assert_true(lslam3_pipeline_next_due(p) == INT64_MAX);
    /* the ids as they come: 0 is a landmark's, -1 none */
    fm.utime = 200000;
    fm.n = 3;
    fm.range[1] = fm.range[2] = 3.0f;
    fm.id[0] = 0;
    fm.id[1] = 5;
    fm.id[2] = -1;
    assert_int_equal(lslam3_pipeline_features3d(p, &fm), LSLAM_OK);
    assert_int_equal(p->sph[0].id, 0);
    assert_int_equal(p->sph[1].id, 5);
    assert_int_equal(p->sph[2].id, LSLAM_ID_UNKNOWN);
    free(f);
    free(r);
    free(p);
}

/* the rotation of a unit quaternion {w, x, y, z}, row-major, in double */
static void rot_of_quat(const double q[4], double R[9])
{
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    const double M[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                         2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                         2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)};
    memcpy(R, M, sizeof(M));
}

/* pose_t's orientation of a rotation (lslam_lcm_quat_of): unit, w >= 0, and the rotation again -
 * over random rotations and the half turns about each axis (every branch) */
static void the_published_orientation_is_the_rotation(void **state)
{
    (void)state;
    uint64_t s = 99;
    for (int i = 0; i < 2003; i++) {
        double q[4];
        if (i < 3) { /* half turns about x, y, z: the trace -1 branches */
            memset(q, 0, sizeof(q));
            q[1 + i] = 1.0;
        } else {
            double n = 0;
            for (int k = 0; k < 4; k++) {
                s = s * 6364136223846793005ull + 1442695040888963407ull;
                q[k] = (double)(s >> 11) / 9007199254740992.0 - 0.5;
                n += q[k] * q[k];
            }
            for (int k = 0; k < 4; k++) q[k] /= sqrt(n);
        }
        double Rd[9];
        rot_of_quat(q, Rd);
        float R[9];
        for (int k = 0; k < 9; k++) R[k] = (float)Rd[k];
        double out[4];
        lslam_lcm_quat_of(R, out);
        assert_true(fabs(out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3] - 1.0) < 1e-12);
        assert_true(out[0] >= 0.0);
        double Ro[9];
        rot_of_quat(out, Ro);
        for (int k = 0; k < 9; k++) {
            if (fabs(Ro[k] - Rd[k]) > 2e-6) fail_msg("rotation %d entry %d: %.9f for %.9f", i, k, Ro[k], Rd[k]);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_drive_over_lcm_is_the_direct_loop),
        cmocka_unit_test(bad_packets_and_controls_are_refused),
        cmocka_unit_test(the_runner_keeps_the_vehicles_clock),
        cmocka_unit_test(the_published_orientation_is_the_rotation),
    };
    return cmocka_run_group_tests_name("pipeline3", tests, NULL, NULL);
}
