/* rig_socketcan.h - the SocketCAN half of the Linux port: a CAN_RAW socket
 * with a kernel filter on one node's id slot (PROTOCOL.md: id & 0x1F == node,
 * standard data frames only), non-blocking receive, and a transmit that waits
 * briefly for socket buffer space instead of dropping.
 *
 * Frames move a batch per system call (recvmmsg, sendmmsg; Linux >= 3.0):
 * rig_socketcan_recv hands out one frame at a time from the batch the last
 * recvmmsg read, and rig_socketcan_send queues its frame, in order, until
 * rig_socketcan_flush (or a full queue) sends the queue. */
#ifndef RIG_SOCKETCAN_H
#define RIG_SOCKETCAN_H

#include <linux/can.h>
#include <stdint.h>

/* Frames per recvmmsg / sendmmsg. */
#define RIG_SOCKETCAN_BATCH 64u

typedef struct rig_socketcan {
    int fd;
    uint32_t tx_dropped; /* monotonic: frames the kernel would not take */
    struct can_frame rx[RIG_SOCKETCAN_BATCH];
    unsigned rx_len[RIG_SOCKETCAN_BATCH]; /* bytes of each record read */
    unsigned rx_count, rx_next;           /* read by the last recvmmsg, handed out */
    struct can_frame tx[RIG_SOCKETCAN_BATCH];
    unsigned tx_count; /* queued, not sent yet */
} rig_socketcan_t;

/* Opens and binds `channel` with the node filter. 0, or -1 with errno set. */
int rig_socketcan_open(rig_socketcan_t *s, const char *channel, uint8_t node);
/* One frame if available: 1 with id/data/len, 0 when none, -1 on error. */
int rig_socketcan_recv(rig_socketcan_t *s, uint32_t *id, uint8_t *data, uint8_t *len);
/* Blocks up to timeout_ms for a frame to be readable: 1 readable, 0 timeout. */
int rig_socketcan_wait(rig_socketcan_t *s, int timeout_ms);
/* Queues one classic frame (a full queue is sent first); 0, or -1 when the
 * queue could not be sent (its frames counted in tx_dropped). */
int rig_socketcan_send(rig_socketcan_t *s, uint32_t id, const uint8_t *data, uint8_t len);
/* Sends every queued frame, in order; 0, or -1 (the frames the kernel would
 * not take counted in tx_dropped). */
int rig_socketcan_flush(rig_socketcan_t *s);
/* Frames the kernel dropped at our full receive queue so far: the socket's
 * own count (SO_MEMINFO, Linux >= 4.7; 0 where the kernel cannot say). */
uint32_t rig_socketcan_rx_dropped(const rig_socketcan_t *s);
/* Flushes, then closes. */
void rig_socketcan_close(rig_socketcan_t *s);

#endif /* RIG_SOCKETCAN_H */
