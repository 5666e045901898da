/// @file hf_controller_app.h
/// The logic of the hf-controller process between the LCM bridge and the core, without LCM,
/// clocks or stdio (so tests drive it with encoded messages and no socket): modes, the mission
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
#ifndef HF_CONTROLLER_APP_H
#define HF_CONTROLLER_APP_H

#include "hf_controller.h"
#include "hf_lcm_bridge.h"
#include "hf_vessel.h"

#ifdef __cplusplus
extern "C" {
#endif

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
    hf_bridge_fb_t fb;
    bool have_fb;
    hf_mask_t all; ///< every thruster of the vessel

    /* mission */
    int pending; ///< 0 none, 1 a set point (sp_req), 2 the track (track)
    hf_bridge_setpoint_t sp_req;
    hf_bridge_track_t track;
    bool have_track;
    bool have_target;
    hf_real_t target[HF_DOF]; ///< DP target of the control point in force
    hf_waypoint_t wp[HF_GUID_MAX_WP];
    const char *refusal; ///< why the last request was refused (static string), NULL if none

    /* outputs */
    hf_real_t angle_cmd[HF_MAX_THRUSTERS]; ///< last commanded angles
    hf_mask_t ready;                       ///< readiness used in the last tick
    int64_t answered_seq;                  ///< seq of the last command (-1 none)
    hf_ctlapp_counters_t count;
} hf_ctlapp_t;

/// Operating limit for set points and waypoint steps, m: max(10 length_m, 200).
hf_real_t hf_ctlapp_max_sp_dist_m(const hf_vessel_t *v);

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

/// The all-stop command (thrust 0, rpm 0, nothing enabled, the last commanded angles), seq -1.
void hf_ctlapp_stop_cmd(const hf_ctlapp_t *a, int64_t now_us, holdfast_thruster_command_t *cmd);

#ifdef __cplusplus
}
#endif
#endif
