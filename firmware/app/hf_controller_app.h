/// @file hf_controller_app.h
/// The logic of the hf-controller process between the LCM bridge and the core, without LCM,
/// clocks or stdio (so tests drive it with encoded messages and no socket; only the state file,
/// hf_ctlapp_state_save / _load, uses POSIX file calls): modes, the mission
/// (set points and waypoints, with the operating-limit checks), thruster readiness from the
/// drives' fault bits, one core tick per call, and the outgoing HF_CMD / HF_STATUS content.
/// docs/controller.md describes the behaviour; hf_controller_main.c runs it on LCM.
///
/// Modes: IDLE (start-up; all thrust zero, the core is not ticked), DP, TRACK. Leaving IDLE
/// resets the core (a fresh estimate from the next measurement). A mission request (set point
/// or TRACK with waypoints) is checked against the operating limits when the position of the
/// control point is known (the estimate, or before the estimator runs the measurement of the
/// tick); until then it waits (the latest request wins). A refused request is counted and the
/// previous one stays in force.
///
/// Operating limits (docs/controller.md): a DP target at most max_sp_dist_m = max(10 L, 200 m)
/// (L = the vessel's length) from the present control-point position; each waypoint at most
/// max_sp_dist_m from the previous one (the first from the present position); speed limits not
/// above the vessel's max_speed; plus the static checks of hf_bridge_decode_setpoint / _waypoints.
/// Mission changes are rate-limited (HF_CTLAPP_MISSION_BURST at once, then one per
/// HF_CTLAPP_MISSION_PERIOD_S); a stop (IDLE) never is.
///
/// Reliability (docs/safety.md): measurements are checked in order (a repeated or backward
/// seq, a sim time not increasing, a wall timestamp in the future: rejected and counted per
/// reason), a compass repeating one value bit for bit is taken as frozen, position loss is
/// dead-reckoned for hf_ctlapp_dead_reckoning_s() then the vessel's safe behaviour starts,
/// and thruster faults are detected from the feedback (hf_thrfault) and the thruster set not
/// ready. Every command is clamped into its thruster's rating at the end (a second line of
/// defence behind the core's own limits).
#ifndef HF_CONTROLLER_APP_H
#define HF_CONTROLLER_APP_H

#include "hf_controller.h"
#include "hf_lcm_bridge.h"
#include "hf_thrfault.h"
#include "hf_vessel.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Mission changes accepted at once before the rate limit applies.
#define HF_CTLAPP_MISSION_BURST 5
/// Then one mission change per this period, s.
#define HF_CTLAPP_MISSION_PERIOD_S 1.0
/// A measurement whose wall-clock timestamp is this far ahead of the controller's clock (its
/// last tick; real time only, not in lockstep) is rejected (REJ_TIME_FUTURE), us; so is one whose
/// sim time runs ahead of its seq by more than HF_CTLAPP_FUTURE_SIM_S beyond the tick period.
#define HF_CTLAPP_FUTURE_US    5000000
#define HF_CTLAPP_FUTURE_SIM_S 60.0
/// After this many consecutive out-of-order measurements that are in order among themselves,
/// the stream is taken as restarted (a sender's new count) and followed again.
#define HF_CTLAPP_RESYNC_N 20U
/// A compass sample repeating the previous fresh value bit for bit this many times in a row,
/// while the vessel turned by more than HF_CTLAPP_HEADING_FROZEN_TURN_RAD meanwhile (rate gyro,
/// else the estimate) or the estimator's gate rejected it, is taken as frozen: the heading is
/// not fused until it changes.
#define HF_CTLAPP_HEADING_FROZEN_N        10U
#define HF_CTLAPP_HEADING_FROZEN_TURN_RAD (0.5 * 3.14159265358979323846 / 180.0)
/// The still rule (no turn needed, no gyro needed): a compass whose output dithers (its
/// resolution, the smallest change between two of its fresh values, at most
/// HF_CTLAPP_HEADING_DITHER times its noise, estimated as the RMS over about
/// HF_CTLAPP_HEADING_STAT_N samples of the changes the yaw rate does not explain, divided by
/// sqrt 2; armed after HF_CTLAPP_HEADING_STAT_MIN samples) that repeats one value bit for bit
/// for HF_CTLAPP_HEADING_STILL_S and at least HF_CTLAPP_HEADING_STILL_N fresh samples is
/// frozen. docs/safety.md section 4 gives the false-alarm probability.
#define HF_CTLAPP_HEADING_STILL_S  10.0
#define HF_CTLAPP_HEADING_STILL_N  20U
#define HF_CTLAPP_HEADING_DITHER   0.25
#define HF_CTLAPP_HEADING_STAT_N   1000.0
#define HF_CTLAPP_HEADING_STAT_MIN 100U
/// The dead-reckoning alarm (ALARM_DEAD_RECKONING) is raised this long after the last fused
/// position fix, s.
#define HF_CTLAPP_DR_FLAG_S 3.0
/// Lockstep: at most this many predict-only core ticks for measurements the plant did not
/// publish (a seq gap), before the tick that answers the next one.
#define HF_CTLAPP_MAX_CATCHUP 50
/// A stuck azimuth used at its fixed angle: the angle in use follows the reported one when they
/// differ by more than this, rad (1 deg).
#define HF_CTLAPP_FIXED_ANGLE_MOVE_RAD HF_R(0.017453292519943295)
/// Thruster feedback older than this is stale (ALARM_FEEDBACK_STALE; detection paused), s.
#define HF_CTLAPP_FB_STALE_S 2.0

/// The mission kept across a restart (hf_ctlapp_state_*): a record older than this when it is
/// read back is ignored, s; the record is rewritten at least this often while running, s.
#define HF_CTLAPP_STATE_MAX_AGE_S 120.0
#define HF_CTLAPP_STATE_REFRESH_S 10.0
/// Size of a state record, bytes (at most).
#define HF_CTLAPP_STATE_BYTES 1536

/// Counters since hf_ctlapp_init.
typedef struct {
    uint32_t ticks;                       ///< hf_ctlapp_tick calls
    uint32_t core_ticks;                  ///< ticks that ran the core (DP / TRACK)
    uint32_t rx[HF_BRIDGE_RX_COUNT];      ///< messages received per channel
    uint32_t dropped[HF_BRIDGE_RX_COUNT]; ///< messages dropped whole (bad buffer / content)
    uint32_t meas_bad;        ///< measurements with a valid-flagged channel NaN (channel dropped)
    uint32_t meas_rejected;   ///< measurements the estimator rejected (NaN, innovation gate)
    uint32_t fb_nonfinite;    ///< feedback with non-finite values (fault bits used, angles not)
    uint32_t sp_refused;      ///< set points refused (content or operating limits)
    uint32_t wp_refused;      ///< waypoint lists / TRACK requests refused
    uint32_t saturated;       ///< core ticks with an axis short of its demand
    uint32_t ready_changes;   ///< readiness mask changes taken from HF_THR_FB
    uint32_t before_period;   ///< lockstep: measurements answered with zero thrust before the
                              ///< tick period was known (the first one)
    uint32_t period_mismatch; ///< lockstep: measurement spacing different from the period
    uint32_t restarts;        ///< lockstep: new plant runs (seq back to a smaller value)
    /// Measurements (or channels) not fused, per HOLDFAST_CONTROLLER_STATUS_T_REJ_* reason.
    uint32_t meas_rej[HOLDFAST_CONTROLLER_STATUS_T_REJ_COUNT];
    uint32_t resyncs;          ///< measurement streams followed again after HF_CTLAPP_RESYNC_N
    uint32_t rate_limited;     ///< mission changes refused by the rate limit
    uint32_t thr_faults;       ///< thruster faults detected from the feedback
    uint32_t pos_lost;         ///< times the position-lost safe behaviour started
    uint32_t meas_lost;        ///< times the measurement-lost safe behaviour (thrust zero) started
    uint32_t clamped;          ///< command values the final clamp had to correct (expected 0)
    uint32_t catchup_ticks;    ///< lockstep: predict-only core ticks for unpublished measurements
    uint32_t fixed_angle_sets; ///< stuck azimuths given (or moved to) a fixed angle in the core
    uint32_t heading_still;    ///< compass freezes found by the still rule (no turn needed)
    uint32_t fixed_angle_refused; ///< stuck azimuths left out: reported angle outside its range
    uint32_t restored;            ///< missions restored from a state record
    uint32_t state_saves;         ///< state records written
} hf_ctlapp_counters_t;

/// Timing of the tick, from the loop (hf_rt), for HF_STATUS.
typedef struct {
    int64_t now_us;        ///< wall clock, us since the Unix epoch (message timestamps)
    bool lockstep;         ///< the command answers the newest measurement's seq
    int32_t jitter_us;     ///< this tick's release latency (0 in lockstep)
    int32_t jitter_max_us; ///< largest so far
    uint32_t overruns;     ///< overruns so far
} hf_ctlapp_tick_in_t;

/// State (caller-owned, about 40 kB: keep it static).
typedef struct {
    hf_vessel_t vessel;
    hf_real_t max_sp_dist_m; ///< operating limit (see the file comment)
    bool learn_period;       ///< dt from the measurements' sim_time_us (lockstep)
    hf_real_t dt_s;          ///< tick period in use (0 until known)
    int64_t dt_us;
    bool core_ok;            ///< the core is initialised
    hf_status_t core_status; ///< hf_controller_init's result (HF_OK before the first init)
    hf_controller_config_t cfg;
    hf_controller_t ctl;
    hf_controller_output_t out;
    bool out_valid; ///< out holds a core tick since the last reset

    hf_bridge_mode_t mode;
    bool need_reset; ///< the next activation resets the core

    /* inputs */
    hf_bridge_meas_t meas;
    bool have_meas, meas_new;
    int64_t prev_seq, prev_sim_us;
    int64_t acc_seq, acc_sim_us; ///< the last measurement accepted in order (-1 none)
    hf_real_t acc_age_s;         ///< time since it was accepted (ticks times the period)
    int64_t now_us_last;         ///< the wall clock of the last tick (0 before the first)
    int64_t cand_seq;            ///< resync: the last out-of-order seq
    int64_t cand_sim_us;         ///< resync: its sim time
    uint32_t cand_n;             ///< resync: out-of-order measurements in order among themselves
    double last_heading;         ///< the previous fresh compass value (frozen check)
    uint32_t heading_same;       ///< fresh compass values equal to the previous one in a row
    bool heading_gated;          ///< the gate rejected a fix heading during that repetition
    double heading_turn_rad;     ///< yaw rate integrated over that repetition, rad
    int64_t heading_last_us;     ///< sim time of the previous fresh compass value
    bool heading_frozen;
    int64_t heading_run_us; ///< sim time of the first sample of the current repetition
    double hdg_d2;          ///< still rule: mean square of the unexplained changes, rad^2
    double hdg_q;           ///< still rule: smallest nonzero change seen, rad (resolution)
    uint32_t hdg_n;         ///< still rule: changes that went into hdg_d2
    hf_bridge_fb_t fb;
    bool have_fb;
    bool fb_new;                            ///< feedback received since the last tick
    hf_real_t fb_age_s;                     ///< time since the last feedback
    hf_thrfault_t tf;                       ///< thruster fault detection (configured with the core)
    hf_mask_t enabled_prev;                 ///< enabled mask of the last command
    hf_real_t thrust_cmd[HF_MAX_THRUSTERS]; ///< last commanded thrusts, N
    hf_mask_t fixed_mask;                   ///< stuck azimuths used at a fixed angle
    hf_real_t fixed_angle[HF_MAX_THRUSTERS]; ///< the angle in use for each, rad (command frame)

    /* reliability */
    hf_real_t dr_limit_s;   ///< hf_ctlapp_dead_reckoning_s of the vessel
    hf_real_t since_fix_s;  ///< time since the last fused position fix
    hf_real_t since_meas_s; ///< time since the last usable measurement (fix or compass)
    bool pos_lost;          ///< the position-lost safe behaviour is active
    bool meas_lost;         ///< the measurement-lost safe behaviour is active (thrust zero)
    hf_real_t tokens;       ///< mission-change rate limit: changes available now
    hf_mask_t all;          ///< every thruster of the vessel

    /* mission */
    int pending; ///< 0 none, 1 a set point (sp_req), 2 the track (track)
    hf_bridge_setpoint_t sp_req;
    hf_bridge_track_t track;
    bool have_track;
    bool have_target;
    hf_real_t target[HF_DOF]; ///< DP target of the control point in force
    hf_waypoint_t wp[HF_GUID_MAX_WP];
    hf_real_t target_depth_m;         ///< depth target of the DP mission (NaN: none)
    hf_real_t target_speed[HF_DOF];   ///< speed limits of the DP mission (NaN: the vessel's)
    hf_bridge_track_t track_in_force; ///< the waypoint list of the TRACK mission in force
    uint32_t mission_gen;             ///< +1 whenever the mission in force changes
    bool state_saved;                 ///< a state record was written
    uint32_t state_gen;               ///< mission_gen of the last record written
    int64_t state_us;                 ///< wall clock of the last record written, us
    bool restored;                    ///< a restored mission waits for the position
    size_t restored_len;              ///< its record (kept as read until applied)
    uint8_t restored_buf[HF_CTLAPP_STATE_BYTES];
    const char *refusal;  ///< why the last request was refused (static string), NULL if none
    int32_t refusal_code; ///< HOLDFAST_CONTROLLER_STATUS_T_REFUSE_* of the last refusal

    /* outputs */
    hf_real_t angle_cmd[HF_MAX_THRUSTERS]; ///< last commanded angles
    hf_mask_t ready;                       ///< readiness used in the last tick
    int64_t answered_seq;                  ///< seq of the last command (-1 none)
    hf_ctlapp_counters_t count;
} hf_ctlapp_t;

/// Operating limit for set points and waypoint steps, m: max(10 length_m, 200).
hf_real_t hf_ctlapp_max_sp_dist_m(const hf_vessel_t *v);

/// Dead-reckoning time of the vessel, s: how long the controller keeps controlling on the
/// estimator's prediction alone after the last fused position fix before the safe behaviour
/// starts. 60 s for a surface vessel, 10 s for a vehicle with a depth loop (docs/safety.md
/// gives the reasons).
hf_real_t hf_ctlapp_dead_reckoning_s(const hf_vessel_t *v);

/// Set up for the vessel (copied). dt_s > 0: the tick period (real time); dt_s == 0: learn it
/// from the measurements (lockstep: sim_time_us / seq of the first measurement with seq > 0;
/// until then each measurement is answered with zero thrust; a measurement whose seq is below
/// the previous one starts a new run: IDLE, the period learned again). Mode IDLE. Returns the
/// core's init error (HF_E_*) for a fixed dt_s, HF_E_ARG for NULL / negative or non-finite dt_s.
hf_status_t hf_ctlapp_init(hf_ctlapp_t *a, const hf_vessel_t *v, hf_real_t dt_s);

/// A received message (hf_bridge_rx_fn signature with the app as user). Decodes, counts and
/// drops what must not be used; a measurement is kept for the next tick (meas_new), feedback
/// replaces the readiness, a set point / waypoint list becomes the pending request (IDLE at
/// once). Never fails.
void hf_ctlapp_rx(void *app, hf_bridge_rx_t chan, const void *data, size_t len);

/// One tick: resolve the pending request, run the core (DP / TRACK) on the newest measurement
/// (fused once: a tick without a new measurement only predicts), and fill the command and the
/// status. A thruster reported FAILED / POWER_LOST gets zero thrust and is left out of the
/// allocation in this very tick. Never fails; every command is finite and within its rating.
void hf_ctlapp_tick(hf_ctlapp_t *a, const hf_ctlapp_tick_in_t *ti, holdfast_thruster_command_t *cmd,
                    holdfast_controller_status_t *st);

/// The mission in force as a state record (docs/safety.md section 6): the vessel it belongs
/// to, now_us (wall clock, us), the mode, the DP target (control point x, y, heading; depth;
/// speed limits) or the TRACK waypoint list from the waypoint being approached, a CRC-32;
/// host byte order (the file stays on its machine). While a restored mission waits for the
/// position, the record it came from (its age keeps running). Returns the size (at most
/// HF_CTLAPP_STATE_BYTES), 0 for NULL or a too small buffer.
size_t hf_ctlapp_state_encode(const hf_ctlapp_t *a, int64_t now_us, uint8_t *buf, size_t cap);

/// Read a state record back (after hf_ctlapp_init): 0 when a DP or TRACK mission was restored
/// (it becomes the pending request, applied once the position is known, with the operating-
/// limit checks of any request: a target farther than max(10 L, 200 m) from where the vessel
/// is now is refused); 1 when the record says IDLE (nothing to do); -EBADMSG (size, CRC,
/// format or content), -EXDEV (another vessel), -ESTALE (older than HF_CTLAPP_STATE_MAX_AGE_S
/// or more than 1 s in the future): ignored, the controller starts in IDLE as without a file.
int hf_ctlapp_state_restore(hf_ctlapp_t *a, const uint8_t *buf, size_t len, int64_t now_us);

/// A state record is due: never written, the mission changed since, or
/// HF_CTLAPP_STATE_REFRESH_S elapsed since the last one (so its age says how long ago the
/// controller was alive with it).
bool hf_ctlapp_state_due(const hf_ctlapp_t *a, int64_t now_us);

/// Write the record to `path` atomically: to `path`.tmp (mode 0600), then rename() over path
/// (a reader sees the old record or the new one, never a part; no fsync: a controller crash
/// keeps the page cache, and a record torn by a power loss fails its CRC). 0, or -errno.
int hf_ctlapp_state_save(hf_ctlapp_t *a, const char *path, int64_t now_us);

/// Read `path` and hf_ctlapp_state_restore it: its result, or -errno (-ENOENT: no file).
int hf_ctlapp_state_load(hf_ctlapp_t *a, const char *path, int64_t now_us);

/// One sentence for a hf_ctlapp_state_load / _restore result (static string).
const char *hf_ctlapp_state_strerror(int code);

/// The all-stop command (thrust 0, rpm 0, nothing enabled, the last commanded angles), seq -1.
void hf_ctlapp_stop_cmd(const hf_ctlapp_t *a, int64_t now_us, holdfast_thruster_command_t *cmd);

#ifdef __cplusplus
}
#endif
#endif
