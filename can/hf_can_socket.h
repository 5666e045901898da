/// @file hf_can_socket.h
/// Linux SocketCAN raw socket for the holdfast thruster bus (docs/can.md, "Controller side"),
/// shared by the controller (firmware/port/hf_can_link) and the plant's drive emulation.
///
/// One hf_can_socket_t is one CAN_RAW socket bound to a named interface, in one of two roles:
///  - transmit (cfg.rx false): write only. CAN_RAW_FILTER is set to no filter at all, so the
///    socket receives nothing and its receive queue never fills; frames still loop back to the
///    other sockets of the host (candump, the plant on vcan).
///  - receive (cfg.rx true): CAN_RAW_FILTER on exactly cfg.ids (11-bit, exact match), error
///    frames enabled (CAN_RAW_ERR_FILTER = CAN_ERR_MASK) and classified into the counters;
///    optionally socket receive timestamps (SO_TIMESTAMPING software, else SO_TIMESTAMP).
///    A receive socket may also send (the plant's drives answer on theirs).
///
/// Never blocking: the socket is SOCK_NONBLOCK; hf_can_socket_send() makes one write() and
/// hf_can_socket_recv() one recvmsg(). A full queue (ENOBUFS, EAGAIN) drops the frame and
/// counts it; a write shorter than a frame is counted and reported. The interface going down
/// (ENETDOWN, ENODEV, ENXIO: also when it is deleted and created again with a new index)
/// closes the socket and counts it; hf_can_socket_maintain(), called once per tick, reopens it
/// at most once per cfg.retry_us, so a down interface costs no syscall per frame. While down,
/// send returns HF_CAN_SOCK_DOWN (the frame counted in tx_down) and recv HF_CAN_SOCK_DOWN.
///
/// The syscalls go through an ops table (hf_can_ops_t): hf_can_ops_linux() is the real one;
/// tests pass a fake (this is how ENOBUFS, short writes, error frames, bus-off and ENETDOWN are
/// tested on a host without AF_CAN). No heap, no stdio, no thread; C99 + POSIX, Linux only.
///
/// Classic CAN by default (struct can_frame, CAN_MTU = 16 bytes per write and read). CAN FD as
/// an option (cfg.fd, docs/can.md "CAN FD"): CAN_RAW_FD_FRAMES is set on the socket, every
/// frame is sent as a struct canfd_frame (CANFD_MTU = 72 bytes, one write, checked whole) with
/// CANFD_FDF and, with cfg.brs, CANFD_BRS (bit-rate switch) in its flags, the same 8-byte
/// payload; a read returns CAN_MTU (a classic frame, accepted too: an FD node receives both) or
/// CANFD_MTU bytes. The interface must carry FD frames (MTU 72: `ip link set can0 mtu 72` on
/// vcan, `type can ... fd on` on a real controller), else every write fails with EINVAL.
#ifndef HF_CAN_SOCKET_H
#define HF_CAN_SOCKET_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <sys/socket.h>
#include <sys/types.h>

#include "hf_can_codec.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Identifiers a receive socket filters on, at most.
#define HF_CAN_SOCKET_MAX_IDS 64u
/// Interface name length, bytes, including the terminating NUL (IFNAMSIZ).
#define HF_CAN_SOCKET_IFNAME 16u

/// The syscalls the socket uses. Every function returns what the libc call returns and sets
/// errno as it does; `ctx` is passed through unchanged (the fake's state).
typedef struct {
    int (*socket)(void *ctx, int domain, int type, int protocol);
    int (*bind)(void *ctx, int fd, const struct sockaddr *addr, socklen_t len);
    int (*setsockopt)(void *ctx, int fd, int level, int name, const void *val, socklen_t len);
    ssize_t (*write)(void *ctx, int fd, const void *buf, size_t len);
    /// The read: recvmsg() (a struct can_frame into msg->msg_iov[0]; timestamps in the
    /// control buffer). Called with flags MSG_DONTWAIT.
    ssize_t (*read)(void *ctx, int fd, struct msghdr *msg, int flags);
    int (*close)(void *ctx, int fd);
    /// if_nametoindex(): the interface index, 0 (errno set) if there is none by that name.
    unsigned (*if_index)(void *ctx, const char *name);
    void *ctx;
} hf_can_ops_t;

/// The real syscalls (libc). Never NULL.
const hf_can_ops_t *hf_can_ops_linux(void);

/// Status of a socket call. Zero and positive: nothing went wrong; negative: counted failures.
typedef enum {
    HF_CAN_SOCK_OK = 0,       ///< frame written whole / a data frame received
    HF_CAN_SOCK_EMPTY = 1,    ///< recv: nothing waiting (EAGAIN)
    HF_CAN_SOCK_ERRFRAME = 2, ///< recv: an error frame (counted; *frame holds it, id with
                              ///< CAN_ERR_FLAG); call recv again for the next frame
    HF_CAN_SOCK_DROPPED = -1, ///< send: queue full (ENOBUFS / EAGAIN), the frame is dropped
    HF_CAN_SOCK_SHORT = -2,   ///< send: fewer bytes written than a frame; recv: short read,
                              ///< or an FD frame of more than 8 bytes (no holdfast frame is)
    HF_CAN_SOCK_DOWN = -3,    ///< interface down (now or earlier): socket closed, to reopen
    HF_CAN_SOCK_EIO = -4,     ///< any other errno (kept in last_errno)
    HF_CAN_SOCK_EARG = -5     ///< bad argument / configuration, a frame len > 8 or id > 0x7FF
} hf_can_sock_status_t;

/// Counters of one socket, all saturating at UINT32_MAX, never reset except by open.
typedef struct {
    uint32_t tx_frames;      ///< frames written whole
    uint32_t tx_dropped;     ///< frames dropped on a full queue (ENOBUFS, EAGAIN)
    uint32_t tx_short;       ///< writes shorter than a frame (frame lost)
    uint32_t tx_down;        ///< frames not sent because the interface was down
    uint32_t tx_errors;      ///< writes failing with any other errno
    uint32_t rx_frames;      ///< data frames received
    uint32_t rx_short;       ///< reads that were not one whole struct can_frame (or, FD,
                             ///< struct canfd_frame)
    uint32_t rx_fd;          ///< data frames received as CAN FD frames (cfg.fd only)
    uint32_t rx_long;        ///< FD frames refused for a payload above 8 bytes (cfg.fd only)
    uint32_t rx_errors;      ///< reads failing with an errno other than EAGAIN / down
    uint32_t err_frames;     ///< error frames received (every class below counts in these)
    uint32_t err_bus_off;    ///< CAN_ERR_BUSOFF: the controller went bus-off
    uint32_t err_restarted;  ///< CAN_ERR_RESTARTED: restarted after bus-off
    uint32_t err_ctrl;       ///< CAN_ERR_CRTL: controller problems (warning, passive, overflow)
    uint32_t err_passive;    ///< CAN_ERR_CRTL with RX or TX error-passive in data[1]
    uint32_t err_overflow;   ///< CAN_ERR_CRTL with RX or TX buffer overflow in data[1]
    uint32_t err_prot;       ///< CAN_ERR_PROT: protocol violations
    uint32_t err_ack;        ///< CAN_ERR_ACK: no acknowledge (no other node on the bus)
    uint32_t err_bus_error;  ///< CAN_ERR_BUSERROR
    uint32_t err_tx_timeout; ///< CAN_ERR_TX_TIMEOUT
    uint32_t err_lost_arb;   ///< CAN_ERR_LOSTARB
    uint32_t err_trx;        ///< CAN_ERR_TRX: transceiver status
    uint32_t down;           ///< times the interface was found down (socket closed)
    uint32_t reopens;        ///< successful reopens after down
    uint32_t reopen_fails;   ///< reopen attempts that failed (interface still absent)
} hf_can_socket_counters_t;

/// Configuration of one socket.
typedef struct {
    const char *ifname;  ///< interface, e.g. "can0", "vcan0"; shorter than 16 bytes
    bool rx;             ///< false: transmit-only socket; true: receive socket (see file)
    const uint32_t *ids; ///< rx: identifiers to receive (11-bit, exact); n_ids may be 0
    uint32_t n_ids;      ///< rx: number of ids, 0..HF_CAN_SOCKET_MAX_IDS
    bool timestamps;     ///< rx: ask for receive timestamps (a failure only clears this)
    int64_t retry_us;    ///< hf_can_socket_maintain(): reopen attempts at least this far
                         ///< apart, microseconds, >= 0 (0: at every call)
    bool fd;             ///< CAN FD frames (see the file comment); false: classic CAN
    bool brs;            ///< fd: set CANFD_BRS (the data phase at the data bit rate)
} hf_can_socket_config_t;

/// One socket. Caller-owned; read the counters and flags, change nothing.
typedef struct {
    hf_can_ops_t ops;                    ///< copied at open
    char ifname[HF_CAN_SOCKET_IFNAME];   ///< copied at open
    bool rx;                             ///< role
    uint32_t ids[HF_CAN_SOCKET_MAX_IDS]; ///< filter, copied at open
    uint32_t n_ids;                      ///< filter length
    bool want_timestamps;                ///< cfg.timestamps
    int64_t retry_us;                    ///< cfg.retry_us
    bool fd_frames;                      ///< cfg.fd: CAN FD frames
    bool brs;                            ///< cfg.brs (with fd_frames)
    bool last_rx_fd;                     ///< the last frame hf_can_socket_recv returned was
                                         ///< an FD frame
    int fd;                              ///< -1 while down / closed
    bool open;                           ///< between a successful open and close
    bool up;                             ///< fd valid (false after a down, until reopened)
    bool timestamps;                     ///< timestamps granted by the kernel (SO_TIMESTAMPING
                                         ///< or SO_TIMESTAMP), for the current fd
    bool bus_off;                        ///< last bus state error frame said bus-off (cleared
                                         ///< by CAN_ERR_RESTARTED or a received data frame)
    bool retried;                        ///< a reopen was attempted (the next one waits
                                         ///< until retry_us after it)
    int64_t last_retry_us;               ///< time of the last reopen attempt
    int last_errno;                      ///< errno of the last failure, 0 if none
    hf_can_socket_counters_t counters;   ///< see hf_can_socket_counters_t
} hf_can_socket_t;

/// Open and bind the socket. HF_CAN_SOCK_EARG: NULL, empty or too long ifname, n_ids above the
/// maximum, an id above 0x7FF, retry_us < 0, an ops table with a NULL function. HF_CAN_SOCK_EIO
/// (errno in last_errno): no such interface (ENODEV), no AF_CAN (EAFNOSUPPORT), any failing
/// socket / setsockopt / bind; nothing stays open then. An interface that exists but is down
/// opens (the kernel binds it; the first send reports HF_CAN_SOCK_DOWN). ops NULL: the real ones.
hf_can_sock_status_t hf_can_socket_open(hf_can_socket_t *self, const hf_can_socket_config_t *cfg,
                                        const hf_can_ops_t *ops);

/// Send one frame (id 0..0x7FF, len 0..8): exactly one non-blocking write() of a struct
/// can_frame (CAN_MTU bytes), with cfg.fd of a struct canfd_frame (CANFD_MTU bytes), or none
/// while down; HF_CAN_SOCK_OK only when the write took the whole struct. HF_CAN_SOCK_OK,
/// _DROPPED, _SHORT, _DOWN, _EIO (an interface without FD: EINVAL), _EARG; every outcome but
/// _EARG counted.
hf_can_sock_status_t hf_can_socket_send(hf_can_socket_t *self, const hf_can_frame_t *frame);

/// Receive one frame without waiting (with cfg.fd a read of CAN_MTU or CANFD_MTU bytes; which
/// one in self->last_rx_fd): HF_CAN_SOCK_OK (a data frame in *frame, its identifier
/// without flag bits; an extended or RTR frame is returned with CAN_EFF_FLAG / CAN_RTR_FLAG set in
/// id, which the codec refuses), HF_CAN_SOCK_ERRFRAME (counted, classified), HF_CAN_SOCK_EMPTY,
/// _SHORT, _DOWN, _EIO. rx_time_ns (may be NULL): the socket's receive time, CLOCK_REALTIME,
/// nanoseconds, or -1 when the frame carries none. Call in a loop until it returns
/// HF_CAN_SOCK_EMPTY or a negative status, with a bound on frames per tick.
hf_can_sock_status_t hf_can_socket_recv(hf_can_socket_t *self, hf_can_frame_t *frame,
                                        int64_t *rx_time_ns);

/// Once per tick: while down, try to reopen; the first attempt at once, each later one at least
/// retry_us after the previous attempt (an interface that is down but exists binds, so the
/// reopen succeeds and the next send finds it down again: at most one attempt per retry_us).
/// now_us: any monotonic clock, microseconds.
/// Returns true when the socket is up after the call (it was, or the reopen worked).
bool hf_can_socket_maintain(hf_can_socket_t *self, int64_t now_us);

/// Close the socket (the counters stay readable). Safe to call twice or on a failed open.
void hf_can_socket_close(hf_can_socket_t *self);

/// Name of a status, for messages ("ok", "dropped", ...). Never NULL.
const char *hf_can_sock_status_name(hf_can_sock_status_t st);

#ifdef __cplusplus
}
#endif

#endif
