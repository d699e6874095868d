/* The SocketCAN reader through a socketpair (SOCK_SEQPACKET keeps record boundaries as CAN_RAW
 * does): frames read back field by field, a short record and a length above 8 counted and
 * skipped, nothing to read, the peer gone; and the clear error where SocketCAN is missing. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <errno.h>
#include <linux/can.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "linux/socketcan.h"

static void frames_through_a_socketpair(void **state)
{
    (void)state;
    int sv[2];
    assert_int_equal(socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK, 0, sv), 0);
    lslam_socketcan_stats_t st;
    memset(&st, 0, sizeof(st));
    lslam_can_frame_t f;
    int64_t t = 0;
    assert_int_equal(lslam_socketcan_read(sv[0], &f, &t, &st), 0); /* nothing yet */
    struct can_frame cf;
    memset(&cf, 0, sizeof(cf));
    cf.can_id = 0x0B4;
    cf.can_dlc = 8;
    for (int i = 0; i < 8; i++) cf.data[i] = (uint8_t)(0x10 + i);
    assert_int_equal(write(sv[1], &cf, sizeof(cf)), sizeof(cf));
    const char junk[10] = {1, 2, 3};
    assert_int_equal(write(sv[1], junk, sizeof(junk)), sizeof(junk)); /* not a struct can_frame */
    struct can_frame bad = cf;
    bad.can_dlc = 9;
    assert_int_equal(write(sv[1], &bad, sizeof(bad)), sizeof(bad));
    struct can_frame ext = cf;
    ext.can_id = 0x12345678u | CAN_EFF_FLAG;
    ext.can_dlc = 3;
    assert_int_equal(write(sv[1], &ext, sizeof(ext)), sizeof(ext));
    assert_int_equal(lslam_socketcan_read(sv[0], &f, &t, &st), 1);
    assert_int_equal(f.id, 0x0B4);
    assert_int_equal(f.len, 8);
    assert_int_equal(f.data[7], 0x17);
    assert_true(t > 1600000000000000LL); /* no kernel stamp on a socketpair: the reader's clock */
    assert_int_equal(st.no_stamp, 1);
    assert_int_equal(lslam_socketcan_read(sv[0], &f, &t, &st), 1); /* the junk and the bad one skipped */
    assert_int_equal(f.id, 0x12345678u | LSLAM_CAN_EFF_FLAG);
    assert_int_equal(f.len, 3);
    assert_int_equal(st.short_reads, 1);
    assert_int_equal(st.bad_dlc, 1);
    assert_int_equal(st.frames, 2);
    assert_int_equal(lslam_socketcan_read(sv[0], &f, &t, &st), 0);
    close(sv[1]);
    errno = 0;
    assert_int_equal(lslam_socketcan_read(sv[0], &f, &t, &st), -1); /* the peer is gone */
    assert_int_equal(errno, EPIPE);
    close(sv[0]);
    assert_int_equal(lslam_socketcan_read(sv[0], &f, &t, &st), -1); /* a closed fd */
    assert_int_equal(errno, EBADF);
}

static void opening_says_why_it_cannot(void **state)
{
    (void)state;
    char err[256];
    assert_int_equal(lslam_socketcan_open("averyveryverylongname0", NULL, 0, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "longer than"));
    const int fd = lslam_socketcan_open("nosuchcan0", NULL, 0, err, sizeof(err));
    if (fd >= 0) {
        close(fd);
        fail_msg("a CAN socket on an interface that does not exist");
    }
    /* this kernel without SocketCAN, or with it but no such interface: either is named */
    assert_true(strstr(err, "no SocketCAN") != NULL || strstr(err, "no CAN interface 'nosuchcan0'") != NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(frames_through_a_socketpair),
        cmocka_unit_test(opening_says_why_it_cannot),
    };
    return cmocka_run_group_tests_name("socketcan", tests, NULL, NULL);
}
