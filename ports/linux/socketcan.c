/* SocketCAN reader (socketcan.h). */
#include "socketcan.h"

#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

_Static_assert(sizeof(struct can_frame) == 16, "struct can_frame");
_Static_assert(CAN_EFF_FLAG == LSLAM_CAN_EFF_FLAG && CAN_RTR_FLAG == LSLAM_CAN_RTR_FLAG &&
                   CAN_ERR_FLAG == LSLAM_CAN_ERR_FLAG,
               "lslam_can_frame_t keeps Linux's can_id flags");

int lslam_socketcan_open(const char *ifname, const uint32_t *ids, size_t n_ids, char *err, size_t errlen)
{
    if (strlen(ifname) >= IFNAMSIZ) {
        snprintf(err, errlen, "CAN interface name '%s' is longer than %d characters", ifname, IFNAMSIZ - 1);
        return -1;
    }
    const int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) {
        snprintf(err, errlen, "cannot open a CAN socket: %s%s", strerror(errno),
                 errno == EAFNOSUPPORT ? " (this kernel has no SocketCAN: modprobe can can-raw)" : "");
        return -1;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof(ifr));
    snprintf(ifr.ifr_name, sizeof(ifr.ifr_name), "%s", ifname);
    if (ioctl(fd, SIOCGIFINDEX, &ifr) != 0) {
        snprintf(err, errlen, "no CAN interface '%s': %s", ifname, strerror(errno));
        close(fd);
        return -1;
    }
    if (n_ids > 0) {
        struct can_filter flt[16];
        if (n_ids > 16) n_ids = 16;
        for (size_t i = 0; i < n_ids; i++) {
            flt[i].can_id = ids[i];
            flt[i].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
        }
        if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, flt, (socklen_t)(n_ids * sizeof(flt[0]))) != 0) {
            snprintf(err, errlen, "cannot set the CAN filters: %s", strerror(errno));
            close(fd);
            return -1;
        }
    }
    /* error frames too: counted by the decoder */
    const can_err_mask_t em = CAN_ERR_MASK;
    (void)setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &em, sizeof(em));
    const int on = 1;
    (void)setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof(on));
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof(addr));
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof(addr)) != 0) {
        snprintf(err, errlen, "cannot bind to CAN interface '%s': %s", ifname, strerror(errno));
        close(fd);
        return -1;
    }
    return fd;
}

int lslam_socketcan_read(int fd, lslam_can_frame_t *f, int64_t *t_us, lslam_socketcan_stats_t *st)
{
    for (;;) {
        struct can_frame cf;
        char ctrl[CMSG_SPACE(sizeof(struct timeval))];
        struct iovec iov = {&cf, sizeof(cf)};
        struct msghdr msg;
        memset(&msg, 0, sizeof(msg));
        msg.msg_iov = &iov;
        msg.msg_iovlen = 1;
        msg.msg_control = ctrl;
        msg.msg_controllen = sizeof(ctrl);
        const ssize_t n = recvmsg(fd, &msg, MSG_DONTWAIT);
        if (n < 0) {
            if (errno == EINTR) continue;
            if (errno == EAGAIN || errno == EWOULDBLOCK) return 0;
            return -1;
        }
        if (n == 0) {
            errno = EPIPE; /* the peer closed (a socketpair) */
            return -1;
        }
        if ((size_t)n != sizeof(cf) || (msg.msg_flags & MSG_TRUNC)) {
            st->short_reads++;
            continue;
        }
        if (cf.can_dlc > 8) {
            st->bad_dlc++;
            continue;
        }
        int stamped = 0;
        for (struct cmsghdr *c = CMSG_FIRSTHDR(&msg); c != NULL; c = CMSG_NXTHDR(&msg, c)) {
            if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_TIMESTAMP) {
                struct timeval tv;
                memcpy(&tv, CMSG_DATA(c), sizeof(tv));
                *t_us = (int64_t)tv.tv_sec * 1000000 + tv.tv_usec;
                stamped = 1;
            }
        }
        if (!stamped) {
            struct timespec ts;
            clock_gettime(CLOCK_REALTIME, &ts);
            *t_us = (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
            st->no_stamp++;
        }
        f->id = cf.can_id;
        f->len = cf.can_dlc;
        memcpy(f->data, cf.data, 8);
        st->frames++;
        return 1;
    }
}
