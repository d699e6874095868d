/* The CAN odometry decoder (ports/can/can_odom.c) and the candump format (ports/can/candump.c):
 * every refusal counted and never fed, samples with the held steering, the rolling counters,
 * round trips; the candump parser against can-utils' own log2long reading of the same log. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "can/can_odom.h"
#include "can/candump.h"
#include "gen/vehicle_can.h"
#include "helpers.h"
#include "tmpdir.h"

static lslam_can_frame_t frame_of(float v, float s, int which, uint8_t counter, uint8_t valid)
{
    lslam_can_frame_t f;
    memset(&f, 0, sizeof(f));
    f.len = 8;
    if (which == 0) {
        const struct vehicle_can_wheel_speed_t m = {v, counter, valid};
        f.id = VEHICLE_CAN_WHEEL_SPEED_FRAME_ID;
        vehicle_can_wheel_speed_pack(f.data, &m, 8);
    } else {
        const struct vehicle_can_steering_t m = {s, valid, counter};
        f.id = VEHICLE_CAN_STEERING_FRAME_ID;
        vehicle_can_steering_pack(f.data, &m, 8);
    }
    return f;
}

static void samples_use_the_held_fresh_steering(void **state)
{
    (void)state;
    lslam_can_odom_t d;
    lslam_can_odom_init(&d, 0);
    assert_int_equal(d.max_age_us, 100000); /* 4 cycles of the DBC's 25 ms */
    lslam_can_sample_t s;
    lslam_can_frame_t ws = frame_of(3.5f, 0, 0, 0, 1);
    assert_int_equal(lslam_can_odom_decode(&d, &ws, 1000, &s), LSLAM_CAN_REFUSED); /* no steering yet */
    assert_int_equal(d.cnt.no_steering, 1);
    lslam_can_frame_t st = frame_of(0, -0.25f, 1, 0, 1);
    assert_int_equal(lslam_can_odom_decode(&d, &st, 2000, &s), LSLAM_CAN_HELD);
    ws = frame_of(3.5f, 0, 0, 1, 1);
    assert_int_equal(lslam_can_odom_decode(&d, &ws, 2000, &s), LSLAM_CAN_SAMPLE);
    assert_true(s.v_mps == 3.5f && s.steer_rad == -0.25f && s.t_us == 2000);
    /* the steering ages: 100 ms is still fresh, beyond is stale */
    ws = frame_of(-2.0f, 0, 0, 2, 1);
    assert_int_equal(lslam_can_odom_decode(&d, &ws, 102000, &s), LSLAM_CAN_SAMPLE);
    assert_true(s.v_mps == -2.0f); /* reversing */
    ws = frame_of(1.0f, 0, 0, 3, 1);
    assert_int_equal(lslam_can_odom_decode(&d, &ws, 102001, &s), LSLAM_CAN_REFUSED);
    assert_int_equal(d.cnt.stale, 1);
    assert_int_equal(d.cnt.samples, 2);
    assert_int_equal(d.cnt.counter_gaps, 0);
}

static void every_bad_frame_is_refused_and_counted(void **state)
{
    (void)state;
    lslam_can_odom_t d;
    lslam_can_odom_init(&d, 0);
    lslam_can_sample_t s;
    int64_t t = 0;
    lslam_can_frame_t st = frame_of(0, 0.1f, 1, 0, 1);
    assert_int_equal(lslam_can_odom_decode(&d, &st, t += 10, &s), LSLAM_CAN_HELD);
    lslam_can_frame_t f = frame_of(1.0f, 0, 0, 0, 1);
    /* the bus's other units: passed by and counted, not refused (an id the DBC does not have,
     * standard or extended, and remote requests for such an id) */
    f.id = 0x123;
    assert_int_equal(lslam_can_odom_decode(&d, &f, t += 10, &s), LSLAM_CAN_FOREIGN);
    assert_int_equal(d.cnt.unknown_id, 1);
    f.id = 0x123u | LSLAM_CAN_RTR_FLAG;
    assert_int_equal(lslam_can_odom_decode(&d, &f, t += 10, &s), LSLAM_CAN_FOREIGN);
    assert_int_equal(d.cnt.unknown_id, 2);
    assert_int_equal(d.cnt.remote, 0);
    f = frame_of(1.0f, 0, 0, 0, 1);
    f.len = 7;
    assert_int_equal(lslam_can_odom_decode(&d, &f, t += 10, &s), LSLAM_CAN_REFUSED);
    assert_int_equal(d.cnt.bad_length, 1);
    f = frame_of(1.0f, 0, 0, 0, 1);
    f.id |= LSLAM_CAN_ERR_FLAG;
    assert_int_equal(lslam_can_odom_decode(&d, &f, t += 10, &s), LSLAM_CAN_REFUSED);
    f = frame_of(1.0f, 0, 0, 0, 1);
    f.id |= LSLAM_CAN_RTR_FLAG;
    assert_int_equal(lslam_can_odom_decode(&d, &f, t += 10, &s), LSLAM_CAN_REFUSED);
    f = frame_of(1.0f, 0, 0, 0, 1);
    f.id |= LSLAM_CAN_EFF_FLAG; /* our id's number as an extended id: another frame */
    assert_int_equal(lslam_can_odom_decode(&d, &f, t += 10, &s), LSLAM_CAN_FOREIGN);
    assert_int_equal(d.cnt.error_frames, 1);
    assert_int_equal(d.cnt.remote, 1);
    assert_int_equal(d.cnt.extended, 1);
    /* beyond the DBC's ranges, or not a number */
    f = frame_of(60.0f, 0, 0, 0, 1);
    assert_int_equal(lslam_can_odom_decode(&d, &f, t += 10, &s), LSLAM_CAN_REFUSED);
    f = frame_of(NAN, 0, 0, 0, 1);
    assert_int_equal(lslam_can_odom_decode(&d, &f, t += 10, &s), LSLAM_CAN_REFUSED);
    f = frame_of(0, 1.3f, 1, 1, 1);
    assert_int_equal(lslam_can_odom_decode(&d, &f, t += 10, &s), LSLAM_CAN_REFUSED);
    f = frame_of(0, INFINITY, 1, 1, 1);
    assert_int_equal(lslam_can_odom_decode(&d, &f, t += 10, &s), LSLAM_CAN_REFUSED);
    assert_int_equal(d.cnt.out_of_range, 4);
    assert_true(d.steer_rad == 0.1f); /* nothing refused changed the held steering */
    /* the validity bit */
    f = frame_of(0, 0.5f, 1, 1, 0);
    assert_int_equal(lslam_can_odom_decode(&d, &f, t += 10, &s), LSLAM_CAN_REFUSED);
    f = frame_of(2.0f, 0, 0, 1, 0);
    assert_int_equal(lslam_can_odom_decode(&d, &f, t += 10, &s), LSLAM_CAN_REFUSED);
    assert_int_equal(d.cnt.invalid, 2);
    assert_true(d.steer_rad == 0.1f);
    /* a frame older than the last */
    f = frame_of(2.0f, 0, 0, 2, 1);
    assert_int_equal(lslam_can_odom_decode(&d, &f, t - 5, &s), LSLAM_CAN_REFUSED);
    assert_int_equal(d.cnt.time_backwards, 1);
    assert_int_equal(d.cnt.samples, 0);
}

static void counter_jumps_are_counted(void **state)
{
    (void)state;
    lslam_can_odom_t d;
    lslam_can_odom_init(&d, 0);
    lslam_can_sample_t s;
    const uint8_t seq[] = {14, 15, 0, 1, 3, 4, 4, 5};
    int64_t t = 0;
    for (size_t i = 0; i < sizeof(seq); i++) {
        lslam_can_frame_t st = frame_of(0, 0.0f, 1, seq[i], 1);
        lslam_can_odom_decode(&d, &st, t += 25000, &s);
    }
    assert_int_equal(d.cnt.counter_gaps, 2); /* 1 -> 3 and 4 -> 4; 15 -> 0 wraps */
    assert_int_equal(d.cnt.steering, sizeof(seq));
}

static void encode_decode_round_trip(void **state)
{
    (void)state;
    lslam_rng_t rng;
    lslam_rng_seed(&rng, 3);
    uint8_t counter[2] = {5, 9};
    lslam_can_odom_t d;
    lslam_can_odom_init(&d, 0);
    for (int i = 0; i < 1000; i++) {
        const float v = 100.0f * lslam_rng_uniform(&rng) - 50.0f;
        const float st = 2.4f * lslam_rng_uniform(&rng) - 1.2f;
        lslam_can_frame_t a, b;
        assert_int_equal(lslam_can_odom_encode(v, st, counter, &a, &b), 0);
        lslam_can_sample_t s;
        assert_int_equal(lslam_can_odom_decode(&d, &a, i, &s), LSLAM_CAN_HELD);
        assert_int_equal(lslam_can_odom_decode(&d, &b, i, &s), LSLAM_CAN_SAMPLE);
        assert_true(s.v_mps == v && s.steer_rad == st); /* exact: the DBC's signals are IEEE floats */
    }
    assert_int_equal(d.cnt.counter_gaps, 0);
    lslam_can_frame_t a, b;
    assert_int_equal(lslam_can_odom_encode(51.0f, 0.0f, counter, &a, &b), -1);
    assert_int_equal(lslam_can_odom_encode(1.0f, -1.25f, counter, &a, &b), -1);
}

static void candump_lines(void **state)
{
    (void)state;
    int64_t t;
    char iface[16];
    lslam_can_frame_t f;
    const char *l1 = "(1436509052.249713) can0 123#DEADBEEF\n";
    assert_int_equal(lslam_candump_parse(l1, strlen(l1), &t, iface, &f), LSLAM_CANDUMP_OK);
    assert_true(t == 1436509052249713LL);
    assert_string_equal(iface, "can0");
    assert_int_equal(f.id, 0x123);
    assert_int_equal(f.len, 4);
    assert_int_equal(f.data[0], 0xDE);
    assert_int_equal(f.data[3], 0xEF);
    const char *l2 = "  (1.5)   vcan12   1aB#de.ad.be.ef  T  ";
    assert_int_equal(lslam_candump_parse(l2, strlen(l2), &t, iface, &f), LSLAM_CANDUMP_OK);
    assert_true(t == 1000005); /* the digits after the point are microseconds, as canplayer reads them */
    assert_int_equal(f.id, 0x1AB);
    assert_int_equal(f.len, 4);
    const char *l3 = "(2.000000) can0 12345678#";
    assert_int_equal(lslam_candump_parse(l3, strlen(l3), &t, iface, &f), LSLAM_CANDUMP_OK);
    assert_int_equal(f.id, 0x12345678u | LSLAM_CAN_EFF_FLAG);
    assert_int_equal(f.len, 0);
    const char *l4 = "(2.000000) can0 20000080#0000000000000000";
    assert_int_equal(lslam_candump_parse(l4, strlen(l4), &t, iface, &f), LSLAM_CANDUMP_OK);
    assert_true((f.id & LSLAM_CAN_ERR_FLAG) && !(f.id & LSLAM_CAN_EFF_FLAG));
    const char *l5 = "(2.000000) can0 7FF#R5";
    assert_int_equal(lslam_candump_parse(l5, strlen(l5), &t, iface, &f), LSLAM_CANDUMP_OK);
    assert_true((f.id & LSLAM_CAN_RTR_FLAG) && f.len == 5);
    assert_int_equal(lslam_candump_parse("   \n", 4, &t, iface, &f), LSLAM_CANDUMP_EMPTY);
    const struct {
        const char *line;
        lslam_candump_result_t want;
    } bad[] = {
        {"1.0 can0 123#00", LSLAM_CANDUMP_BAD_TIME},          {"(1) can0 123#00", LSLAM_CANDUMP_BAD_TIME},
        {"(1.1234567) can0 123#00", LSLAM_CANDUMP_BAD_TIME},  {"(1.0 can0 123#00", LSLAM_CANDUMP_BAD_TIME},
        {"(1.0)", LSLAM_CANDUMP_BAD_IFACE},                   {"(1.0)can0 123#00", LSLAM_CANDUMP_BAD_IFACE},
        {"(1.0) abcdefghijklmnopq 123#00", LSLAM_CANDUMP_BAD_IFACE},
        {"(1.0) c\001n0 123#00", LSLAM_CANDUMP_BAD_IFACE}, /* found by fuzz_candump */
        {"(1.0) can0", LSLAM_CANDUMP_BAD_ID},                 {"(1.0) can0 12#00", LSLAM_CANDUMP_BAD_ID},
        {"(1.0) can0 1234#00", LSLAM_CANDUMP_BAD_ID},         {"(1.0) can0 800#00", LSLAM_CANDUMP_BAD_ID},
        {"(1.0) can0 G23#00", LSLAM_CANDUMP_BAD_ID},          {"(1.0) can0 123", LSLAM_CANDUMP_BAD_ID},
        {"(1.0) can0 C0000000#00", LSLAM_CANDUMP_BAD_ID},     {"(1.0) can0 123#0", LSLAM_CANDUMP_BAD_DATA},
        {"(1.0) can0 123#0G", LSLAM_CANDUMP_BAD_DATA},        {"(1.0) can0 123#000000000000000000", LSLAM_CANDUMP_BAD_DATA},
        {"(1.0) can0 123#R9", LSLAM_CANDUMP_BAD_DATA},        {"(1.0) can0 123##1DEADBEEF", LSLAM_CANDUMP_FD},
    };
    for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
        const lslam_candump_result_t r = lslam_candump_parse(bad[i].line, strlen(bad[i].line), &t, iface, &f);
        if (r != bad[i].want) fail_msg("'%s': %d, expected %d", bad[i].line, r, bad[i].want);
        assert_non_null(lslam_candump_str(r));
    }
    /* the writer: candump -l's layout, read back the same */
    char buf[80];
    const lslam_can_frame_t w = {0x0B4, 8, {1, 2, 3, 4, 5, 6, 7, 0xAB}};
    assert_int_equal(lslam_candump_format(buf, sizeof(buf), 21940000, "can0", &w), 46);
    assert_string_equal(buf, "(0000000021.940000) can0 0B4#01020304050607AB\n");
    /* microseconds below 100 000 keep their six digits (unpadded, 21.42 would read 21.000042) */
    assert_int_equal(lslam_candump_format(buf, sizeof(buf), 21000042, "can0", &w), 46);
    assert_string_equal(buf, "(0000000021.000042) can0 0B4#01020304050607AB\n");
    lslam_can_frame_t back;
    assert_int_equal(lslam_candump_parse(buf, strlen(buf), &t, iface, &back), LSLAM_CANDUMP_OK);
    assert_true(t == 21000042 && back.id == w.id && back.len == 8 && back.data[7] == 0xAB);
    assert_int_equal(lslam_candump_format(buf, 10, 0, "can0", &w), -1);
    assert_int_equal(lslam_candump_format(buf, sizeof(buf), -1, "can0", &w), -1);
}

/* our writer's log (and odd lines can-utils accepts) read by log2long: the same frames */
static void candump_against_log2long(void **state)
{
    (void)state;
    if (system("command -v log2long >/dev/null 2>&1") != 0) {
        print_message("SKIP: log2long (can-utils) not installed\n");
        skip();
    }
    char path[300], out[300];
    snprintf(path, sizeof(path), "%s/can.log", g_dir);
    snprintf(out, sizeof(out), "%s/long.txt", g_dir);
    FILE *fp = fopen(path, "w");
    assert_non_null(fp);
    lslam_rng_t rng;
    lslam_rng_seed(&rng, 9);
    enum { N = 600 };
    static lslam_can_frame_t fr[N + 3];
    int64_t t = 1700000000000000LL;
    for (int i = 0; i < N; i++) {
        lslam_can_frame_t *f = &fr[i];
        memset(f, 0, sizeof(*f));
        const uint32_t r = lslam_rng_u32(&rng);
        f->id = (r & 1u) ? (lslam_rng_u32(&rng) & LSLAM_CAN_EFF_MASK) | LSLAM_CAN_EFF_FLAG
                         : lslam_rng_u32(&rng) & LSLAM_CAN_SFF_MASK;
        f->len = (uint8_t)(lslam_rng_u32(&rng) % 9u);
        for (int b = 0; b < f->len; b++) f->data[b] = (uint8_t)lslam_rng_u32(&rng);
        char line[80];
        t += 1 + (int64_t)(lslam_rng_u32(&rng) % 100000u);
        assert_true(lslam_candump_format(line, sizeof(line), t, "can0", f) > 0);
        fputs(line, fp);
    }
    /* lines in the other spellings can-utils reads */
    fputs("(1700000001.000001) can1 1ab#de.ad.be.ef R\n", fp);
    fputs("(1700000001.000002)  can1  7FF#R\n", fp);
    fputs("(1700000001.000003) can1 20000080#0000000000000000\n", fp);
    fclose(fp);
    char cmd[700];
    snprintf(cmd, sizeof(cmd), "log2long < %s > %s", path, out);
    assert_int_equal(system(cmd), 0);
    FILE *in = fopen(path, "r");
    FILE *lg = fopen(out, "r");
    assert_non_null(in);
    assert_non_null(lg);
    char a[200], b[200];
    size_t n = 0;
    while (fgets(a, sizeof(a), in) != NULL) {
        assert_non_null(fgets(b, sizeof(b), lg));
        int64_t tt;
        char iface[16];
        lslam_can_frame_t f;
        assert_int_equal(lslam_candump_parse(a, strlen(a), &tt, iface, &f), LSLAM_CANDUMP_OK);
        /* log2long: "(time)  iface  ID  [len]  bytes ..." or "remote request" / ERRORFRAME */
        char lt[40], li[20], lid[20], llen[8];
        int used = 0;
        assert_int_equal(sscanf(b, "%39s %19s %19s %7s%n", lt, li, lid, llen, &used), 4);
        assert_string_equal(li, iface);
        const unsigned long want_id = strtoul(lid, NULL, 16);
        const uint32_t got_id = (f.id & LSLAM_CAN_EFF_FLAG) ? (f.id & LSLAM_CAN_EFF_MASK)
                                : (f.id & LSLAM_CAN_ERR_FLAG) ? (f.id & (LSLAM_CAN_EFF_MASK | LSLAM_CAN_ERR_FLAG))
                                                               : (f.id & LSLAM_CAN_SFF_MASK);
        if (want_id != got_id) fail_msg("line %zu: id %lx, log2long %s", n + 1, (unsigned long)got_id, lid);
        assert_int_equal((int)strtol(llen + 1, NULL, 10), f.len);
        if (strstr(b, "remote request") != NULL) {
            assert_true(f.id & LSLAM_CAN_RTR_FLAG);
        } else {
            const char *p = b + used;
            for (int k = 0; k < f.len; k++) {
                unsigned x;
                int adv;
                assert_int_equal(sscanf(p, "%2x%n", &x, &adv), 1);
                assert_int_equal(x, f.data[k]);
                p += adv;
            }
        }
        if (n < N) {
            assert_int_equal(f.id, fr[n].id);
            assert_int_equal(f.len, fr[n].len);
            assert_memory_equal(f.data, fr[n].data, f.len);
        }
        n++;
    }
    assert_int_equal(n, N + 3);
    fclose(in);
    fclose(lg);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(samples_use_the_held_fresh_steering),
        cmocka_unit_test(every_bad_frame_is_refused_and_counted),
        cmocka_unit_test(counter_jumps_are_counted),
        cmocka_unit_test(encode_decode_round_trip),
        cmocka_unit_test(candump_lines),
        cmocka_unit_test(candump_against_log2long),
    };
    return cmocka_run_group_tests_name("can", tests, tmpdir_setup, tmpdir_teardown);
}
