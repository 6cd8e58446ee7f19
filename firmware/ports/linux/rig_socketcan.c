/* rig_socketcan.c - see rig_socketcan.h. */
#define _GNU_SOURCE /* recvmmsg, sendmmsg */
#include "rig_socketcan.h"

#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <linux/sock_diag.h>
#include <net/if.h>
#include <poll.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include "rig_proto.h"

int rig_socketcan_open(rig_socketcan_t *s, const char *channel, uint8_t node)
{
    struct ifreq ifr;
    struct sockaddr_can addr;
    struct can_filter flt;
    int fd;

    memset(s, 0, sizeof *s);
    s->fd = -1;
    if (strlen(channel) >= sizeof ifr.ifr_name) {
        errno = ENAMETOOLONG;
        return -1;
    }
    fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        return -1;
    }
    memset(&ifr, 0, sizeof ifr);
    memcpy(ifr.ifr_name, channel, strlen(channel) + 1u);
    if (ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
        close(fd);
        return -1;
    }
    /* the node's slot: (id & 0x1F) == node, standard id, data frame */
    flt.can_id = node;
    flt.can_mask = RIG_PROTO_NODE_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, &flt, sizeof flt) < 0) {
        close(fd);
        return -1;
    }
    {
        /* a host may send a whole preload (1024 frames) in one burst */
        int size = 4 << 20;
        if (setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &size, sizeof size) < 0) {
            (void)setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &size, sizeof size);
        }
        if (setsockopt(fd, SOL_SOCKET, SO_SNDBUFFORCE, &size, sizeof size) < 0) {
            (void)setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &size, sizeof size);
        }
    }
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) < 0) {
        close(fd);
        return -1;
    }
    if (fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK) < 0) {
        close(fd);
        return -1;
    }
    s->fd = fd;
    return 0;
}

/* Reads the next batch (the records of up to RIG_SOCKETCAN_BATCH frames
 * queued now): 1 read, 0 none, -1 error. */
static int fill(rig_socketcan_t *s)
{
    struct mmsghdr msgs[RIG_SOCKETCAN_BATCH];
    struct iovec iov[RIG_SOCKETCAN_BATCH];
    unsigned i;
    int n;
    memset(msgs, 0, sizeof msgs);
    for (i = 0; i < RIG_SOCKETCAN_BATCH; ++i) {
        iov[i].iov_base = &s->rx[i];
        iov[i].iov_len = sizeof s->rx[i];
        msgs[i].msg_hdr.msg_iov = &iov[i];
        msgs[i].msg_hdr.msg_iovlen = 1;
    }
    s->rx_count = 0u;
    s->rx_next = 0u;
    n = recvmmsg(s->fd, msgs, RIG_SOCKETCAN_BATCH, MSG_DONTWAIT, NULL);
    if (n < 0) {
        return ((errno == EAGAIN) || (errno == EWOULDBLOCK) || (errno == EINTR)) ? 0 : -1;
    }
    for (i = 0; i < (unsigned)n; ++i) {
        s->rx_len[i] = ((msgs[i].msg_hdr.msg_flags & MSG_TRUNC) != 0) ? 0u : msgs[i].msg_len;
    }
    s->rx_count = (unsigned)n;
    return n > 0;
}

int rig_socketcan_recv(rig_socketcan_t *s, uint32_t *id, uint8_t *data, uint8_t *len)
{
    const struct can_frame *f;
    for (;;) {
        if (s->rx_next == s->rx_count) {
            int r = fill(s);
            if (r <= 0) {
                return r;
            }
        }
        if (s->rx_len[s->rx_next] == sizeof(struct can_frame)) {
            break;
        }
        ++s->rx_next; /* not a classic frame record: skipped */
    }
    f = &s->rx[s->rx_next++];
    *id = f->can_id & CAN_SFF_MASK;
    *len = (f->can_dlc > 8u) ? 8u : f->can_dlc;
    memcpy(data, f->data, 8u);
    if ((f->can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0u) {
        *id = 0xFFFFFFFFu; /* not a classic data frame of ours */
    }
    return 1;
}

int rig_socketcan_wait(rig_socketcan_t *s, int timeout_ms)
{
    struct pollfd p;
    if (s->rx_next < s->rx_count) {
        return 1; /* read already, not handed out yet */
    }
    p.fd = s->fd;
    p.events = POLLIN;
    p.revents = 0;
    return (poll(&p, 1, timeout_ms) > 0) ? 1 : 0;
}

int rig_socketcan_send(rig_socketcan_t *s, uint32_t id, const uint8_t *data, uint8_t len)
{
    struct can_frame *f;
    int r = 0;
    if (s->tx_count == RIG_SOCKETCAN_BATCH) {
        r = rig_socketcan_flush(s);
    }
    f = &s->tx[s->tx_count++];
    memset(f, 0, sizeof *f);
    f->can_id = id & CAN_SFF_MASK;
    f->can_dlc = (len > 8u) ? 8u : len;
    memcpy(f->data, data, f->can_dlc);
    return r;
}

int rig_socketcan_flush(rig_socketcan_t *s)
{
    struct mmsghdr msgs[RIG_SOCKETCAN_BATCH];
    struct iovec iov[RIG_SOCKETCAN_BATCH];
    unsigned i;
    unsigned sent = 0u;
    int tries = 0;
    if (s->tx_count == 0u) {
        return 0;
    }
    memset(msgs, 0, sizeof msgs);
    for (i = 0; i < s->tx_count; ++i) {
        iov[i].iov_base = &s->tx[i];
        iov[i].iov_len = sizeof s->tx[i];
        msgs[i].msg_hdr.msg_iov = &iov[i];
        msgs[i].msg_hdr.msg_iovlen = 1;
    }
    while ((sent < s->tx_count) && (tries < 50)) {
        int n = sendmmsg(s->fd, &msgs[sent], s->tx_count - sent, MSG_DONTWAIT);
        if (n > 0) {
            sent += (unsigned)n;
            tries = 0;
            continue;
        }
        if ((n < 0) && (errno != EAGAIN) && (errno != ENOBUFS) && (errno != EINTR)) {
            break;
        }
        ++tries;
        {
            struct pollfd p;
            p.fd = s->fd;
            p.events = POLLOUT;
            p.revents = 0;
            (void)poll(&p, 1, 2);
        }
    }
    s->tx_dropped += s->tx_count - sent;
    i = s->tx_count;
    s->tx_count = 0u;
    return (sent == i) ? 0 : -1;
}

uint32_t rig_socketcan_rx_dropped(const rig_socketcan_t *s)
{
    uint32_t mem[SK_MEMINFO_VARS];
    socklen_t len = sizeof mem;
    if (s->fd >= 0 && getsockopt(s->fd, SOL_SOCKET, SO_MEMINFO, mem, &len) == 0 &&
        len >= (socklen_t)((SK_MEMINFO_DROPS + 1) * sizeof mem[0])) {
        return mem[SK_MEMINFO_DROPS];
    }
    return 0u;
}

void rig_socketcan_close(rig_socketcan_t *s)
{
    if (s->fd >= 0) {
        (void)rig_socketcan_flush(s);
        close(s->fd);
        s->fd = -1;
    }
}
