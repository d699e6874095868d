/* The LCM side of the port layer: the fixed-memory decoders against lcm-gen's encoders (every
 * value back, every malformed packet refused with its reason), a scan published over real LCM
 * (memq://) through the pipeline into the filter, and a simulated drive converted to a candump
 * log + an LCM event log and replayed: the same estimates as the direct run. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>
#include <lcm/eventlog.h>
#include <lcm/lcm.h>

#include "helpers.h"
#include "lcm/lcm_msgs.h"
#include "lslam_msg_drive_t.h"
#include "lslam_msg_features_t.h"
#include "lslam_msg_map_t.h"
#include "lslam_msg_planar_lidar_t.h"
#include "gen/vehicle_can.h"
#include "lslam_msg_pose_t.h"
#include "pipeline.h"
#include "replay.h"
#include "sim.h"
#include "tmpdir.h"

static uint8_t g_buf[16384];

static int encode_lidar(int n, int ni, float rad0)
{
    static float r[LSLAM_MAX_BEAMS + 8], in[LSLAM_MAX_BEAMS + 8];
    for (int i = 0; i < n; i++) {
        r[i] = 0.01f * (float)(100 + 7 * i);
        in[i] = (float)(i % 3);
    }
    lslam_msg_planar_lidar_t m = {123456789, n, r, ni, in, rad0, 0.0087266f};
    return lslam_msg_planar_lidar_t_encode(g_buf, 0, sizeof(g_buf), &m);
}

static void decoders_give_back_what_lcm_gen_encoded(void **state)
{
    (void)state;
    static lslam_lidar_msg_t m;
    const int len = encode_lidar(361, 361, -1.5707964f);
    assert_true(len > 0);
    assert_int_equal(lslam_lcm_decode_lidar(g_buf, (size_t)len, &m), LSLAM_LCM_OK);
    assert_true(m.utime == 123456789 && m.n == 361 && m.n_int == 361);
    assert_true(m.ranges[10] == 0.01f * 170.0f && m.intensities[10] == 1.0f && m.rad0 == -1.5707964f);
    /* no intensities is fine */
    const int len0 = encode_lidar(5, 0, 0.0f);
    assert_int_equal(lslam_lcm_decode_lidar(g_buf, (size_t)len0, &m), LSLAM_LCM_OK);
    assert_int_equal(m.n_int, 0);
    float r[3] = {5, 6, 7}, b[3] = {0.1f, -0.2f, 0.3f}, sz[3] = {0.2f, 0.3f, 0.4f};
    lslam_msg_features_t fm = {42, 3, r, b, sz};
    const int fl = lslam_msg_features_t_encode(g_buf, 0, sizeof(g_buf), &fm);
    static lslam_features_msg_t f;
    assert_int_equal(lslam_lcm_decode_features(g_buf, (size_t)fl, &f), LSLAM_LCM_OK);
    assert_true(f.utime == 42 && f.n == 3 && f.range[2] == 7.0f && f.bearing[1] == -0.2f && f.size[0] == 0.2f);
}

static void malformed_packets_are_refused(void **state)
{
    (void)state;
    static lslam_lidar_msg_t m;
    const int len = encode_lidar(20, 20, 0.0f);
    /* every truncation */
    for (int k = 0; k < len; k++) {
        const lslam_lcm_result_t r = lslam_lcm_decode_lidar(g_buf, (size_t)k, &m);
        if (r != LSLAM_LCM_SHORT) fail_msg("truncated to %d of %d bytes: %d", k, len, r);
    }
    /* a byte more */
    assert_int_equal(lslam_lcm_decode_lidar(g_buf, (size_t)len + 1, &m), LSLAM_LCM_TRAILING);
    /* another type: a pose message */
    lslam_msg_pose_t p;
    memset(&p, 0, sizeof(p));
    const int pl = lslam_msg_pose_t_encode(g_buf, 0, sizeof(g_buf), &p);
    assert_int_equal(lslam_lcm_decode_lidar(g_buf, (size_t)pl, &m), LSLAM_LCM_TYPE);
    static lslam_features_msg_t f;
    assert_int_equal(lslam_lcm_decode_features(g_buf, (size_t)pl, &f), LSLAM_LCM_TYPE);
    /* too many beams for the fixed buffer, a negative count, intensities of another length */
    const int big = encode_lidar(LSLAM_MAX_BEAMS + 1, 0, 0.0f);
    assert_int_equal(lslam_lcm_decode_lidar(g_buf, (size_t)big, &m), LSLAM_LCM_TOO_MANY);
    encode_lidar(4, 0, 0.0f);
    g_buf[16] = 0xFF; /* nranges (big-endian int32 after hash and utime) = negative */
    assert_int_equal(lslam_lcm_decode_lidar(g_buf, 64, &m), LSLAM_LCM_TOO_MANY);
    const int mis = encode_lidar(6, 3, 0.0f);
    assert_int_equal(lslam_lcm_decode_lidar(g_buf, (size_t)mis, &m), LSLAM_LCM_MISMATCH);
    assert_non_null(lslam_lcm_str(LSLAM_LCM_MISMATCH));
    /* features: too many */
    static float r[LSLAM_LCM_MAX_FEATURES + 1];
    lslam_msg_features_t fm = {1, LSLAM_LCM_MAX_FEATURES + 1, r, r, r};
    const int fl = lslam_msg_features_t_encode(g_buf, 0, sizeof(g_buf), &fm);
    assert_int_equal(lslam_lcm_decode_features(g_buf, (size_t)fl, &f), LSLAM_LCM_TOO_MANY);
    fm.n = LSLAM_LCM_MAX_FEATURES; /* exactly as many as the buffer holds */
    const int fx = lslam_msg_features_t_encode(g_buf, 0, sizeof(g_buf), &fm);
    assert_int_equal(lslam_lcm_decode_features(g_buf, (size_t)fx, &f), LSLAM_LCM_OK);
    assert_int_equal(f.n, LSLAM_LCM_MAX_FEATURES);
}

typedef struct {
    lslam_pipeline_t *pl;
    int got;
    int bad;
} sub_ctx_t;

/* map_t: a planar and a 6-DoF map's rows back from lcm-gen's encoding (-1 the id none, the xy
 * block of the planar covariance, the sightings); an id or sighting count beyond its field, more
 * rows than the caller holds, a cut or a longer packet refused */
static int encode_map(int64_t id1, int32_t seen1)
{
    static int64_t id[2];
    static float pos[2][3] = {{1.0f, 2.0f, 3.0f}, {-4.0f, 5.5f, 0.25f}};
    static float cov[2][6] = {{0.1f, 0.01f, 0.02f, 0.2f, 0.03f, 0.3f}, {1.0f, -0.5f, 0.0f, 2.0f, 0.0f, 3.0f}};
    static float *pr[2] = {pos[0], pos[1]}, *cr[2] = {cov[0], cov[1]};
    static int8_t conf[2] = {1, 0};
    static int32_t seen[2];
    id[0] = 7;
    id[1] = id1;
    seen[0] = 0;
    seen[1] = seen1;
    lslam_msg_map_t m = {123, 2, id, pr, cr, conf, seen};
    return lslam_msg_map_t_encode(g_buf, 0, sizeof(g_buf), &m);
}

static void a_map_message_decodes_to_the_map_format_rows(void **state)
{
    (void)state;
    lslam_map_landmark_t lm[3];
    uint16_t n = 0;
    int64_t t = 0;
    int len = encode_map(-1, 65535);
    assert_int_equal(lslam_lcm_decode_map(g_buf, (size_t)len, 3u, lm, 3, &n, &t), LSLAM_LCM_OK);
    assert_int_equal(n, 2);
    assert_int_equal(t, 123);
    assert_int_equal(lm[0].id, 7u);
    assert_int_equal(lm[1].id, LSLAM_ID_UNKNOWN); /* -1: none */
    assert_int_equal(lm[0].hits, 0u);
    assert_int_equal(lm[1].hits, 65535u);
    assert_int_equal(lm[0].confirmed, 1u);
    assert_int_equal(lm[1].confirmed, 0u);
    assert_float_equal(lm[1].m[2], 0.25, 0.0);
    assert_float_equal(lm[0].P[5], 0.3, 1e-7);
    assert_int_equal(lslam_lcm_decode_map(g_buf, (size_t)len, 2u, lm, 3, &n, &t), LSLAM_LCM_OK);
    assert_float_equal(lm[1].m[2], 0.0, 0.0); /* planar: x, y */
    assert_float_equal(lm[0].P[0], 0.1, 1e-7);
    assert_float_equal(lm[0].P[1], 0.01, 1e-7);
    assert_float_equal(lm[0].P[2], 0.2, 1e-7); /* the yy of {xx xy xz yy yz zz} */
    assert_int_equal(lslam_lcm_decode_map(g_buf, (size_t)len, 3u, lm, 1, &n, &t), LSLAM_LCM_TOO_MANY);
    assert_int_equal(lslam_lcm_decode_map(g_buf, (size_t)len - 1u, 3u, lm, 3, &n, &t), LSLAM_LCM_SHORT);
    assert_int_equal(lslam_lcm_decode_map(g_buf, (size_t)len + 1u, 3u, lm, 3, &n, &t), LSLAM_LCM_TRAILING);
    assert_int_equal(lslam_lcm_decode_map(g_buf, (size_t)len, 4u, lm, 3, &n, &t), LSLAM_LCM_TYPE);
    len = encode_map((int64_t)UINT32_MAX - 1, 1); /* the largest id there is */
    assert_int_equal(lslam_lcm_decode_map(g_buf, (size_t)len, 2u, lm, 3, &n, &t), LSLAM_LCM_OK);
    assert_int_equal(lm[1].id, UINT32_MAX - 1u);
    const int64_t bad_ids[3] = {-2, (int64_t)UINT32_MAX, (int64_t)1 << 40};
    for (int i = 0; i < 3; i++) {
        len = encode_map(bad_ids[i], 1);
        assert_int_equal(lslam_lcm_decode_map(g_buf, (size_t)len, 2u, lm, 3, &n, &t), LSLAM_LCM_RANGE);
    }
    const int32_t bad_seen[2] = {-1, 65536};
    for (int i = 0; i < 2; i++) {
        len = encode_map(3, bad_seen[i]);
        assert_int_equal(lslam_lcm_decode_map(g_buf, (size_t)len, 3u, lm, 3, &n, &t), LSLAM_LCM_RANGE);
    }
    assert_non_null(strstr(lslam_lcm_str(LSLAM_LCM_RANGE), "range"));
}

static void on_lidar(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    sub_ctx_t *c = user;
    static lslam_lidar_msg_t m;
    if (lslam_lcm_decode_lidar(rbuf->data, rbuf->data_size, &m) != LSLAM_LCM_OK) {
        c->bad++;
        return;
    }
    assert_int_equal(lslam_pipeline_lidar(c->pl, &m, m.utime), LSLAM_OK);
    c->got++;
}

/* a 4-particle L-SLAM at the origin, a runner feeding each sample at once and a pipeline with the
 * tree detector and the ACFR SICK's raw word (0.01 m, 13 bits) on them */
static lslam_pipeline_t *new_pipeline(lslam_filter_t **f, lslam_runner_t **rn)
{
    *f = new_filter();
    *rn = calloc(1, sizeof(**rn));
    lslam_pipeline_t *pl = calloc(1, sizeof(*pl));
    assert_true(*f != NULL && *rn != NULL && pl != NULL);
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_LSLAM, 4);
    const lslam_pose_t s0 = {0, 0, 0};
    assert_int_equal(lslam_init(*f, &p, &s0, 1), LSLAM_OK);
    assert_int_equal(lslam_runner_init(*rn, *f, 0), LSLAM_OK);
    lslam_pipeline_init(pl, *f, *rn, LSLAM_DETECTOR_TREES, 0.01f, 13u);
    return pl;
}

/* a scan of one tree published on real LCM (the in-process provider) reaches the filter */
static void a_scan_over_lcm_reaches_the_filter(void **state)
{
    (void)state;
    lcm_t *lcm = lcm_create("memq://");
    assert_non_null(lcm);
    lslam_filter_t *f;
    lslam_runner_t *rn;
    lslam_pipeline_t *pl = new_pipeline(&f, &rn);
    sub_ctx_t ctx = {pl, 0, 0};
    lcm_subscription_t *sub = lcm_subscribe(lcm, "LIDAR", on_lidar, &ctx);
    /* an ACFR-like scan: no return but four beams 10 m ahead (a trunk of about 0.3 m) */
    static float r[361], in[361];
    for (int i = 0; i < 361; i++) {
        r[i] = (i >= 178 && i < 182) ? 10.0f : 81.91f;
        in[i] = 0.0f;
    }
    lslam_msg_planar_lidar_t m = {500000, 361, r, 361, in, -0.5f * 3.14159265358979f, 3.14159265358979f / 360.0f};
    const int len = lslam_msg_planar_lidar_t_encode(g_buf, 0, sizeof(g_buf), &m);
    assert_int_equal(lcm_publish(lcm, "LIDAR", g_buf, (unsigned)len), 0);
    assert_true(lcm_handle_timeout(lcm, 1000) > 0);
    assert_int_equal(ctx.got, 1);
    assert_int_equal(ctx.bad, 0);
    lslam_runner_event_t ev;
    assert_int_equal(lslam_runner_next(rn, &ev), 1);
    assert_int_equal(ev.kind, LSLAM_SAMPLE_SCAN);
    assert_int_equal(ev.n_obs, 1);
    assert_int_equal(lslam_landmark_count(f, 0), 1);
    lslam_landmark_est_t lm;
    assert_int_equal(lslam_landmark_get(f, 0, 0, &lm), LSLAM_OK);
    assert_true(fabsf(lm.m[0] - 10.15f) < 0.2f && fabsf(lm.m[1]) < 0.1f); /* the trunk's centre */
    /* the raw words the detector read: ranges back to exact counts, no return where none */
    lslam_lidar_msg_t dm;
    memset(&dm, 0, sizeof(dm));
    dm.n = 4;
    dm.n_int = 4;
    dm.ranges[0] = 12.34f;
    dm.ranges[1] = NAN;
    dm.ranges[2] = 100.0f;
    dm.ranges[3] = 12.3479f; /* 1234.79 counts: the nearest count, not the one below */
    dm.intensities[0] = 2.0f;
    uint16_t raw[4];
    lslam_pipeline_raw_words(pl, &dm, raw);
    assert_int_equal(raw[0], 1234 | (2 << 13));
    assert_int_equal(raw[1] & 0x1FFF, 0x1FFF);
    assert_int_equal(raw[2] & 0x1FFF, 0x1FFF);
    assert_int_equal(raw[3] & 0x1FFF, 1235);
    lcm_unsubscribe(lcm, sub);
    lcm_destroy(lcm);
    free(pl);
    free(rn);
    free(f);
}

/* the pipeline's own bookkeeping: the laser's clock put on the arrival clock by the smallest
 * delay seen (the one least delayed by transport), a features message beyond the scan's buffer
 * cut and the cut counted, a refused CAN frame counted and nothing pushed */
static void the_pipeline_keeps_the_smallest_delay_and_counts_what_it_cuts(void **state)
{
    (void)state;
    lslam_filter_t *f;
    lslam_runner_t *rn;
    lslam_pipeline_t *pl = new_pipeline(&f, &rn);
    static lslam_features_msg_t m;
    /* delays 50, 20 and 90 ms: the offset is 50 ms, then 20 ms, and stays 20 ms */
    const int64_t utime[3] = {1000000, 2000000, 3000000};
    const int64_t arrival[3] = {1050000, 2020000, 3090000};
    const int64_t offset[3] = {50000, 20000, 20000};
    memset(&m, 0, sizeof(m));
    for (int k = 0; k < 3; k++) {
        m.utime = utime[k];
        m.n = 0;
        assert_int_equal(lslam_pipeline_features(pl, &m, arrival[k]), LSLAM_OK);
        assert_true(lslam_pipeline_scan_time(pl, utime[k]) == utime[k] + offset[k]);
    }
    assert_int_equal(pl->cnt.feature_scans, 3);
    /* more features than a scan holds: the first LSLAM_MAX_OBS go on, the rest are counted */
    m.utime = 4000000;
    m.n = LSLAM_MAX_OBS + 3;
    for (int q = 0; q < m.n; q++) {
        m.range[q] = 5.0f + 0.1f * (float)q;
        m.bearing[q] = 0.0f;
    }
    assert_int_equal(lslam_pipeline_features(pl, &m, 4020000), LSLAM_OK);
    assert_int_equal(pl->cnt.obs_dropped, 3);
    assert_int_equal(pl->cnt.push_refused, 0);
    /* a CAN frame of another unit (an id the DBC does not have): counted apart, not refused */
    lslam_can_frame_t fr;
    memset(&fr, 0, sizeof(fr));
    fr.id = 0x123;
    fr.len = 8;
    assert_int_equal(lslam_pipeline_can(pl, &fr, 4030000), LSLAM_OK);
    assert_int_equal(pl->cnt.can_foreign, 1);
    assert_int_equal(pl->cnt.can_refused, 0);
    assert_int_equal(pl->can.cnt.unknown_id, 1);
    /* one of ours the decoder refuses (a length not the DBC's): refused, not an error of the call */
    fr.id = VEHICLE_CAN_WHEEL_SPEED_FRAME_ID;
    fr.len = 7;
    assert_int_equal(lslam_pipeline_can(pl, &fr, 4040000), LSLAM_OK);
    assert_int_equal(pl->cnt.can_refused, 1);
    assert_int_equal(pl->cnt.can_foreign, 1);
    assert_int_equal(pl->can.cnt.bad_length, 1);
    free(pl);
    free(rn);
    free(f);
}

/* a one-lap planar-paper drive (seed 5) as a vehicle records it: g_dir/STEM.log and
 * g_dir/STEM.lcmlog, its settings from `source` */
static void converted_drive(const char *stem, const char *source, sim_config_t *c, drive_log_t *g, char can[300],
                            char lcm[300], convert_info_t *ci)
{
    char err[512];
    assert_int_equal(sim_scenario("planar-paper", NULL, NULL, c, err, sizeof(err)), 0);
    c->laps = 1;
    assert_int_equal(sim_run(c, 5, g), 0);
    snprintf(can, 300, "%s/%s.log", g_dir, stem);
    snprintf(lcm, 300, "%s/%s.lcmlog", g_dir, stem);
    if (convert_log(g, source, can, lcm, "can0", "LIDAR", "FEATURES", ci, err, sizeof(err)) != 0) fail_msg("%s", err);
}

/* the replay of drive g's two logs as live runs them (a 50 ms latency window), seed 3 */
static void replay_opts_for(replay_opts_t *ro, const drive_log_t *g, const char *can, const char *lcm,
                            const lslam_params_t *prm)
{
    memset(ro, 0, sizeof(*ro));
    ro->can_path = can;
    ro->lcm_path = lcm;
    ro->lidar_channel = "LIDAR";
    ro->features_channel = "FEATURES";
    ro->prm = *prm;
    ro->seed = 3;
    ro->start[0] = g->meta.start_x;
    ro->start[1] = g->meta.start_y;
    ro->start[2] = g->meta.start_phi;
    ro->window_us = 50000;
    ro->detector = LSLAM_DETECTOR_TREES;
}

/* a simulated drive as a vehicle would record it, replayed: the direct run's estimates */
static void a_converted_drive_replays_to_the_direct_run(void **state)
{
    (void)state;
    sim_config_t c;
    char err[512];
    drive_log_t g;
    char can[300], lcm[300], tum_a[300], tum_b[300];
    convert_info_t ci;
    converted_drive("d", "test", &c, &g, can, lcm, &ci);
    snprintf(tum_a, sizeof(tum_a), "%s/a.tum", g_dir);
    snprintf(tum_b, sizeof(tum_b), "%s/b.tum", g_dir);
    assert_int_equal(ci.lidar, 0);
    assert_true(ci.features > 400 && ci.frames > 6000);
    /* the direct run */
    run_opts_t o;
    memset(&o, 0, sizeof(o));
    run_params_for_log(&g, LSLAM_FILTER_LSLAM, 8, &o.prm);
    o.prm.known_association = 0u;
    o.seed = 3;
    o.trajectory = fopen(tum_a, "w");
    lslam_filter_t *f = new_filter();
    run_result_t r;
    assert_int_equal(run_filter(&g, &o, f, &r), 0);
    fclose(o.trajectory);
    run_result_free(&r);
    /* the replay, with a latency window as live */
    replay_opts_t ro;
    replay_opts_for(&ro, &g, can, lcm, &o.prm);
    ro.trajectory = fopen(tum_b, "w");
    replay_info_t info;
    assert_int_equal(replay_logs(&ro, f, &r, &info, err, sizeof(err)), 0);
    fclose(ro.trajectory);
    assert_int_equal(info.can.samples, g.n_ev - ci.features);
    assert_int_equal(info.runner.late + info.runner.duplicates + info.runner.full, 0);
    assert_int_equal(info.pipeline.can_refused + info.pipeline.push_refused, 0);
    run_result_free(&r);
    char cmd[700];
    snprintf(cmd, sizeof(cmd), "cmp -s %s %s", tum_a, tum_b);
    assert_int_equal(system(cmd), 0);
    free(f);
    log_free(&g);
    sim_config_free(&c);
}

/* replay_logs on the logs a user meets: the drive's settings found in the log; a log cut short
 * replayed up to the cut and said; bytes that are no LCM log, an empty log, a CAN log whose first
 * line is no frame refused; another unit's CAN frame passed by */
static void replay_says_what_it_could_not_use(void **state)
{
    (void)state;
    sim_config_t c;
    char err[512];
    drive_log_t g;
    char can[300], lcm[300], cut[300], bad[300];
    convert_info_t ci;
    converted_drive("r", "sim", &c, &g, can, lcm, &ci);
    snprintf(cut, sizeof(cut), "%s/cut.lcmlog", g_dir);
    snprintf(bad, sizeof(bad), "%s/bad.log", g_dir);
    /* the settings it carries are the drive's */
    static live_conf_t lc;
    char source[64];
    assert_int_equal(replay_find_drive(lcm, "LSLAM_DRIVE", &lc, source, sizeof(source), err, sizeof(err)), 1);
    assert_string_equal(source, "sim");
    assert_true((float)lc.meta.sigma_range == (float)g.meta.sigma_range && lc.meta.vehicle.L_m == g.meta.vehicle.L_m);
    assert_true((float)lc.start[2] == (float)g.meta.start_phi);
    assert_int_equal(replay_find_drive(can, "LSLAM_DRIVE", &lc, source, sizeof(source), err, sizeof(err)), -1);
    assert_non_null(strstr(err, "r.log: not an LCM event log"));
    /* a drive_t with bytes after it in its event, and one cut short: refused, the event named */
    {
        char *text = NULL;
        assert_int_equal(drive_text(&g, &text), 0);
        lslam_msg_drive_t dm = {0, (char *)"sim", text};
        const int len = lslam_msg_drive_t_encoded_size(&dm);
        static uint8_t dbuf[8192];
        assert_true(len + 3 <= (int)sizeof(dbuf));
        assert_int_equal(lslam_msg_drive_t_encode(dbuf, 0, len, &dm), len);
        free(text);
        for (int variant = 0; variant < 2; variant++) {
            char dl[300];
            snprintf(dl, sizeof(dl), "%s/drive%d.lcmlog", g_dir, variant);
            lcm_eventlog_t *el = lcm_eventlog_create(dl, "w");
            assert_non_null(el);
            lcm_eventlog_event_t ev = {0, 1, 11, variant == 0 ? len + 3 : len - 5, (char *)"LSLAM_DRIVE", dbuf};
            assert_int_equal(lcm_eventlog_write_event(el, &ev), 0);
            lcm_eventlog_destroy(el);
            err[0] = '\0';
            assert_int_equal(replay_find_drive(dl, "LSLAM_DRIVE", &lc, source, sizeof(source), err, sizeof(err)), -1);
            if (strstr(err, "(drive_t on LSLAM_DRIVE): not a drive_t") == NULL) fail_msg("refused with: %s", err);
        }
    }
    lslam_params_t prm;
    run_params_for_log(&g, LSLAM_FILTER_LSLAM, 4, &prm);
    replay_opts_t ro;
    replay_opts_for(&ro, &g, can, lcm, &prm);
    ro.drive_channel = "LSLAM_DRIVE";
    lslam_filter_t *f = new_filter();
    run_result_t r;
    replay_info_t info;
    assert_int_equal(replay_logs(&ro, f, &r, &info, err, sizeof(err)), 0);
    assert_string_equal(info.input_error, "");
    assert_int_equal(info.lcm_drive, 1);
    assert_int_equal(info.lcm_other, 0);
    assert_int_equal(info.lcm_events, ci.features + 1);
    const size_t all = r.steps;
    run_result_free(&r);
    /* cut a third of the way, inside an event: what comes before is replayed, the cut is said */
    FILE *in = fopen(lcm, "rb");
    assert_non_null(in);
    static char buf[1 << 20];
    const size_t n = fread(buf, 1, sizeof(buf), in);
    fclose(in);
    tmpdir_write_n(g_dir, "cut.lcmlog", buf, n / 3 + 37);
    ro.lcm_path = cut;
    assert_int_equal(replay_logs(&ro, f, &r, &info, err, sizeof(err)), 0);
    if (strstr(info.input_error, "cut.lcmlog: offset ") == NULL || strstr(info.input_error, "cut short") == NULL)
        fail_msg("the cut is not said: '%s'", info.input_error);
    assert_true(r.steps > all / 4 && r.steps < all / 2);
    run_result_free(&r);
    /* bytes that are no LCM log; an empty one */
    for (size_t i = 0; i < 5000; i++) buf[i] = (char)(i * 2654435761u >> 13);
    tmpdir_write_n(g_dir, "cut.lcmlog", buf, 5000);
    assert_int_equal(replay_logs(&ro, f, &r, &info, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "cut.lcmlog: not an LCM event log"));
    run_result_free(&r);
    tmpdir_write_n(g_dir, "cut.lcmlog", buf, 0);
    assert_int_equal(replay_logs(&ro, f, &r, &info, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "cut.lcmlog: empty: no LCM event in it"));
    run_result_free(&r);
    /* garbage before the first event */
    memcpy(buf, "garbage!", 8);
    in = fopen(lcm, "rb");
    assert_non_null(in);
    const size_t m = fread(buf + 8, 1, sizeof(buf) - 8, in);
    fclose(in);
    tmpdir_write_n(g_dir, "cut.lcmlog", buf, m + 8);
    assert_int_equal(replay_logs(&ro, f, &r, &info, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "cut.lcmlog: offset 0: 8 bytes that are no LCM event before the event at offset 8"));
    run_result_free(&r);
    /* a CAN log whose first line is no frame; one with only another unit's frame */
    ro.lcm_path = lcm;
    tmpdir_write(g_dir, "bad.log", "# recorded on the bench\n(1.000000) can0 0B4#0000000000000000\n");
    ro.can_path = bad;
    assert_int_equal(replay_logs(&ro, f, &r, &info, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "bad.log:1: "));
    run_result_free(&r);
    /* a bad line after a blank one: its own line number */
    tmpdir_write(g_dir, "bad.log", "(1.000000) can0 0B4#0000000000000000\n\n   \nnot a frame\n");
    assert_int_equal(replay_logs(&ro, f, &r, &info, err, sizeof(err)), -1);
    if (strstr(err, "bad.log:4: ") == NULL) fail_msg("the line: %s", err);
    run_result_free(&r);
    tmpdir_write(g_dir, "bad.log", "(1.000000) can0 7AB#00\n");
    assert_int_equal(replay_logs(&ro, f, &r, &info, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "bad.log: no odometry sample in its 1 CAN frames (1 of other units' ids"));
    run_result_free(&r);
    free(f);
    log_free(&g);
    sim_config_free(&c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(decoders_give_back_what_lcm_gen_encoded),
        cmocka_unit_test(malformed_packets_are_refused),
        cmocka_unit_test(a_map_message_decodes_to_the_map_format_rows),
        cmocka_unit_test(a_scan_over_lcm_reaches_the_filter),
        cmocka_unit_test(replay_says_what_it_could_not_use),
        cmocka_unit_test(the_pipeline_keeps_the_smallest_delay_and_counts_what_it_cuts),
        cmocka_unit_test(a_converted_drive_replays_to_the_direct_run),
    };
    return cmocka_run_group_tests_name("lcm", tests, tmpdir_setup, tmpdir_teardown);
}
