/// @file hf_can_link.h
/// The controller's thruster bus (docs/can.md, "Controller side"): hf-controller --can IFACE.
///
/// Per tick, in this order (hf_controller_main.c):
///  1. hf_can_link_poll(): read the drives' frames waiting on the feedback socket (bounded),
///     check each one (kind, length, identifier, CRC, ranges, then the Counter of its
///     identifier) and keep the newest valid ThrFb / DrvStatus per thruster; reopen a socket
///     whose interface went down (at most once per retry_us).
///  2. hf_can_link_deliver(): the controller's thruster feedback (holdfast_thruster_feedback_t,
///     the HF_THR_FB message the LCM bridge would receive), encoded and handed to the app's
///     receive callback with HF_BRIDGE_RX_FEEDBACK, exactly as the LCM bridge hands it a
///     received HF_THR_FB; only when there is news (a frame accepted, a drive's readiness
///     changed, or the first call), so that the app ages its feedback as it does when no
///     HF_THR_FB comes. A drive whose feedback reports a fault passes its bits on; a drive
///     tripped or under local control (DrvStatus State) gets FAULT_FAILED; a drive silent for
///     longer than timeout_us (or never heard for timeout_us after the first tick) gets
///     FAULT_FEEDBACK_LOST | FAULT_FAILED: the app leaves every FAILED thruster out of the
///     allocation in that very tick. A value sent Invalid sets FAULT_FEEDBACK_LOST (angles then
///     not used) and reads 0. Only an accepted frame restarts a drive's silence clock. A drive
///     back after a silence longer than timeout_us is accepted from its first frame: that
///     frame (its CRC checked) re-synchronises the Counter of its identifier, as AUTOSAR E2E
///     after a timeout, whatever its step, except a repeat of the last accepted Counter (a
///     replay of the drive's last frame stays refused after a timeout too).
///  3. the app's tick, then hf_can_link_send(): one ThrCmd per thruster from the tick's
///     holdfast_thruster_command_t (Counter and CRC by the codec) and the CtrlHeartbeat (at most
///     once per heartbeat_us), each one non-blocking write.
///
/// "now_us" is the clock the controller ticks on (lockstep: the measurement's sim_time_us; real
/// time: CLOCK_MONOTONIC): the timeout is in that clock. A now_us smaller than the previous one
/// (a new plant run in lockstep) restarts every drive's silence clock and counter sequence.
///
/// No heap, no blocking call, no stdio. The sockets are hf_can_socket_t (can/hf_can_socket.h)
/// on the ops given at open (tests use a fake).
#ifndef HF_CAN_LINK_H
#define HF_CAN_LINK_H

#include <stdbool.h>
#include <stdint.h>

#include "hf_can_codec.h"
#include "hf_can_socket.h"
#include "hf_lcm_bridge.h"
#include "hf_rt.h"
#include "holdfast_thruster_command_t.h"
#include "holdfast_thruster_feedback_t.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Defaults of hf_can_link_config_t (hf_can_link_default_config()).
#define HF_CAN_LINK_TIMEOUT_US_DEFAULT   500000  ///< drive silent this long: not ready
#define HF_CAN_LINK_RETRY_US_DEFAULT     1000000 ///< reopen attempts this far apart
#define HF_CAN_LINK_HEARTBEAT_US_DEFAULT 100000  ///< heartbeat period (10 Hz)
#define HF_CAN_LINK_MAX_RX_DEFAULT       256     ///< frames read per poll at most

/// Configuration.
typedef struct {
    const char *ifname;         ///< CAN interface ("can0", "vcan0")
    uint32_t n_thrusters;       ///< thrusters of the vessel, 1..16
    int64_t timeout_us;         ///< > 0: feedback silence after which a drive is not ready
    int64_t retry_us;           ///< >= 0: socket reopen interval while the interface is down
    int64_t heartbeat_us;       ///< >= 0: least spacing of heartbeats (0: one per send)
    uint32_t max_rx_per_poll;   ///< >= 1: frames handled per hf_can_link_poll at most
    hf_can_seq_config_t fb_seq; ///< Counter tolerance of ThrFb and DrvStatus (docs/can.md)
    /// Receive timestamps and the tick-to-wire latency: the feedback socket also receives the
    /// controller's own command frames (looped back by the kernel, after transmission on a
    /// real controller) with their socket timestamp; latency = that time - the tick's
    /// wall-clock time given to hf_can_link_send.
    bool latency;
    /// CAN FD frames on both sockets (hf_can_socket_config_t.fd; docs/can.md "CAN FD"): the
    /// same frames, Counter and CRC, sent as struct canfd_frame; FD and classic frames read.
    bool fd;
    bool brs; ///< with fd: bit-rate switch (CANFD_BRS) on the frames sent
} hf_can_link_config_t;

/// Counters since open, saturating.
typedef struct {
    uint32_t tx_cmd;         ///< command frames written
    uint32_t tx_heartbeat;   ///< heartbeats written
    uint32_t tx_invalid;     ///< commands sent with an Invalid set point (value out of the
                             ///< codec's range or not finite: the drive stops)
    uint32_t tx_failed;      ///< frames not written (dropped, short, down, error): see socket
    uint32_t rx_fb;          ///< ThrFb accepted
    uint32_t rx_status;      ///< DrvStatus accepted
    uint32_t rx_bad_crc;     ///< frames refused for their CRC
    uint32_t rx_bad_counter; ///< frames refused for their Counter (repeat / jump)
    uint32_t rx_bad_frame;   ///< frames refused for length, identifier or range
    uint32_t rx_resync;      ///< Counter sequences re-synchronised by the first frame of a
                             ///< drive after a silence beyond the timeout
    uint32_t rx_other;       ///< frames of another kind or thruster >= n (ignored)
    uint32_t rx_own;         ///< own command frames seen (latency measurement)
    uint32_t drive_timeouts; ///< drives that went silent beyond the timeout (transitions)
    uint32_t drive_faults;   ///< transitions of a drive to reporting FAILED/POWER_LOST/tripped
    uint32_t delivered;      ///< feedback messages handed to the app
} hf_can_link_counters_t;

/// What the link knows of one drive.
typedef struct {
    bool have_fb;               ///< a ThrFb accepted since open / restart
    int64_t last_fb_us;         ///< now_us of the poll that accepted the newest ThrFb
    hf_can_thr_fb_t fb;         ///< newest accepted ThrFb
    bool have_status;           ///< a DrvStatus accepted
    hf_can_drv_status_t status; ///< newest accepted DrvStatus
    bool timed_out;             ///< silent beyond the timeout at the last deliver
    bool faulted;               ///< not ready for a reported fault at the last deliver
    hf_can_seq_t seq_fb;        ///< Counter check of ThrFb
    hf_can_seq_t seq_status;    ///< Counter check of DrvStatus
    uint8_t tx_counter;         ///< Counter of the next ThrCmd
} hf_can_link_drive_t;

/// The link (caller-owned, keep it static: about 12 kB).
typedef struct {
    hf_can_link_config_t cfg;
    hf_can_socket_t tx; ///< command socket (write only)
    hf_can_socket_t rx; ///< feedback socket (ThrFb, DrvStatus of the n drives; error frames)
    hf_can_link_drive_t drive[HF_CAN_MAX_THRUSTERS];
    uint8_t hb_counter;   ///< Counter of the next heartbeat
    bool hb_sent;         ///< a heartbeat was sent
    int64_t last_hb_us;   ///< now_us of the last heartbeat
    bool started;         ///< a poll / deliver has set start_us
    int64_t start_us;     ///< silence clock origin of drives never heard
    int64_t last_now_us;  ///< newest now_us seen (a smaller one restarts)
    int64_t tick_wall_us; ///< wall time of the last send (latency reference)
    bool fresh;           ///< news since the last delivery (frame accepted, readiness change)
    bool delivered;       ///< a feedback was delivered since open / restart
    hf_rt_hist_t latency; ///< tick-to-wire latency, us (cfg.latency)
    hf_can_link_counters_t count;
    holdfast_thruster_feedback_t fb_msg; ///< the last delivered feedback
    uint8_t fb_buf[1024];                ///< its encoding
} hf_can_link_t;

/// The defaults (timeouts above, fb_seq max_lost 3 / max_repeat 0, latency off) for ifname and
/// n_thrusters.
hf_can_link_config_t hf_can_link_default_config(const char *ifname, uint32_t n_thrusters);

/// Open both sockets on cfg->ifname with `ops` (NULL: the real syscalls). Returns HF_CAN_SOCK_OK,
/// HF_CAN_SOCK_EARG (bad configuration: n_thrusters 0 or > 16, timeout_us <= 0, retry_us or
/// heartbeat_us < 0, max_rx_per_poll 0, fb_seq refused by hf_can_seq_init), or the failing
/// socket's status (HF_CAN_SOCK_EIO, errno in link->tx.last_errno / link->rx.last_errno, both
/// closed then).
hf_can_sock_status_t hf_can_link_open(hf_can_link_t *link, const hf_can_link_config_t *cfg,
                                      const hf_can_ops_t *ops);

/// Close both sockets (counters stay).
void hf_can_link_close(hf_can_link_t *link);

/// Handle one received frame at now_us (what hf_can_link_poll does with each; public for
/// tests). rx_time_ns: its socket timestamp, -1 if none.
void hf_can_link_rx_frame(hf_can_link_t *link, const hf_can_frame_t *frame, int64_t rx_time_ns,
                          int64_t now_us);

/// Reopen sockets that are down (hf_can_socket_maintain), then read at most max_rx_per_poll
/// frames. Returns the number of data frames handled.
uint32_t hf_can_link_poll(hf_can_link_t *link, int64_t now_us);

/// Build the thruster feedback for now_us into link->fb_msg (sim_time_us = now_us,
/// timestamp_us = wall_us) and return it.
const holdfast_thruster_feedback_t *hf_can_link_feedback(hf_can_link_t *link, int64_t now_us,
                                                         int64_t wall_us);

/// hf_can_link_feedback, encoded, handed to rx(user, HF_BRIDGE_RX_FEEDBACK, bytes, len) (the
/// app's hf_ctlapp_rx) when there is news (see the file comment). Returns 1 delivered, 0 nothing
/// new, -EMSGSIZE the encoding failed, -EINVAL NULL link / rx.
int hf_can_link_deliver(hf_can_link_t *link, int64_t now_us, int64_t wall_us, hf_bridge_rx_fn rx,
                        void *user);

/// Build one command frame (for thruster i of cmd) with the given counter, without sending:
/// rpm finite -> SpMode Speed (speed_rps = rpm / 60), else SpMode Thrust; angle NaN -> hold;
/// Enable from enabled_mask bit i; CtrlMode from cmd->mode (IDLE when unknown). A set point the
/// codec refuses (out of its range, infinite) is sent Invalid (*invalid set true).
hf_can_status_t hf_can_link_cmd_frame(const holdfast_thruster_command_t *cmd, uint32_t i,
                                      uint8_t counter, hf_can_frame_t *out, bool *invalid);

/// Send the tick's commands: the heartbeat first when heartbeat_us has passed since the last
/// (available_mask: the thrusters the allocation used; health OK when all n are available,
/// DEGRADED when some, FAULT when none), then ThrCmd 0..n-1. wall_us: the tick's wall-clock
/// time (latency reference). Never blocks; returns the number of frames written whole.
uint32_t hf_can_link_send(hf_can_link_t *link, const holdfast_thruster_command_t *cmd,
                          uint32_t available_mask, int64_t now_us, int64_t wall_us);

#ifdef __cplusplus
}
#endif
#endif
