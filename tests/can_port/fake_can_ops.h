/// @file fake_can_ops.h
/// A fake SocketCAN (hf_can_ops_t) for host tests: one interface whose existence, index and
/// up/down state the test sets; a receive queue of frames (data and error frames) the test
/// fills, delivered through each socket's CAN_RAW_FILTER / CAN_RAW_ERR_FILTER as the kernel
/// would; a log of every frame written; scripted write results (ENOBUFS, EAGAIN, short writes).
/// Behaviour copied from the kernel's raw CAN: bind to a down interface works and the first
/// write then fails with ENETDOWN; a read on a socket whose interface went down fails once with
/// ENETDOWN; writes to a down interface fail with ENETDOWN. CAN FD as the kernel has it: a
/// socket with CAN_RAW_FD_FRAMES may write CANFD_MTU bytes when the interface's MTU is
/// CANFD_MTU (else EINVAL), and receives FD frames as CANFD_MTU reads (a socket without the
/// option never sees them); classic frames are CAN_MTU reads on every socket.
#ifndef FAKE_CAN_OPS_H
#define FAKE_CAN_OPS_H

#include <stdbool.h>
#include <stdint.h>

#include <linux/can.h>

#include "hf_can_socket.h"

#define FAKE_MAX_FDS     8
#define FAKE_MAX_FILTERS 64
#define FAKE_MAX_LOG     4096
#define FAKE_MAX_QUEUE   512
#define FAKE_MAX_SCRIPT  64

typedef struct {
    bool used;
    bool bound;
    unsigned ifindex; ///< bound to
    int type;         ///< socket type flags as passed
    bool filter_set;
    uint32_t n_filters;
    struct can_filter filters[FAKE_MAX_FILTERS];
    can_err_mask_t err_mask;
    bool timestamping; ///< SO_TIMESTAMPING set
    bool fd_frames;    ///< CAN_RAW_FD_FRAMES set
    bool pending_netdown;
} fake_fd_t;

typedef struct {
    /* the interface */
    char ifname[16];
    bool exists;
    bool up;
    unsigned ifindex;
    bool no_af_can; ///< socket() fails with EAFNOSUPPORT
    unsigned mtu;   ///< the interface's MTU: CAN_MTU (default) or CANFD_MTU
    bool no_fd;     ///< setsockopt(CAN_RAW_FD_FRAMES) fails with ENOPROTOOPT (an old kernel)
    /* sockets */
    fake_fd_t fd[FAKE_MAX_FDS];
    uint32_t n_socket, n_close, n_write_calls, n_read_calls;
    /* written frames (whole writes only) */
    struct can_frame log[FAKE_MAX_LOG];
    int log_fd[FAKE_MAX_LOG];
    unsigned log_mtu[FAKE_MAX_LOG];  ///< bytes of that write: CAN_MTU or CANFD_MTU
    uint8_t log_flags[FAKE_MAX_LOG]; ///< the canfd_frame flags of an FD write, else 0
    uint32_t n_log;
    /* scripted write results, consumed one per write: 0 = normal, > 0 = return that many bytes
       (short), < 0 = fail with -value as errno */
    int script[FAKE_MAX_SCRIPT];
    uint32_t n_script, script_pos;
    /* frames waiting for readers */
    struct canfd_frame queue[FAKE_MAX_QUEUE];
    unsigned queue_mtu[FAKE_MAX_QUEUE]; ///< CAN_MTU: a classic frame; CANFD_MTU: an FD frame
    uint32_t q_head, q_tail;
    int64_t rx_time_ns; ///< timestamp put on received frames (when the socket asked for one)
} fake_can_t;

/// Reset: interface `name` exists, up, index 3; nothing queued, logged or scripted.
void fake_can_init(fake_can_t *f, const char *name);
/// The ops table with ctx = f.
hf_can_ops_t fake_can_ops(fake_can_t *f);
/// Queue a frame for the readers (id with flag bits as SocketCAN has them).
void fake_can_push(fake_can_t *f, uint32_t can_id, uint8_t len, const uint8_t *data);
/// Queue a CAN FD frame (len 0..64, flags CANFD_BRS / CANFD_ESI / CANFD_FDF).
void fake_can_push_fd(fake_can_t *f, uint32_t can_id, uint8_t len, const uint8_t *data,
                      uint8_t flags);
/// Queue a holdfast frame.
void fake_can_push_frame(fake_can_t *f, const hf_can_frame_t *fr);
/// Append scripted write results.
void fake_can_script(fake_can_t *f, int result);
/// Take the interface down (sockets bound to it get one ENETDOWN on read) or up.
void fake_can_set_up(fake_can_t *f, bool up);
/// Open sockets (not closed).
uint32_t fake_can_open_fds(const fake_can_t *f);

#endif
