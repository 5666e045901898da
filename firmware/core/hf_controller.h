/// @file hf_controller.h
/// The controller tick: estimator -> guidance -> control -> allocation -> thruster commands,
/// for either vessel (shuttle tanker with minimum-power allocation, ROV with Walsh allocation
/// and a depth loop on its vertical thrusters).
///
///   1. EKF wave filter (hf_ekf.h) on the measured pose, predicted with last tick's achieved
///      thrust: LF pose, body velocity, bias.
///   2. Guidance (hf_guidance.h) on the controlled point (control_point_m of the vessel: the
///      tanker's BLS, the ROV's centre): DP set point through the reference model, or track.
///   3. PD + windowed anti-windup integral (hf_pid.h, [DP-tanker] eq. 14-16) on the control-point
///      error in the body frame, plus (optional, beyond the paper) reference feed-forward
///      M R^T a_d + D R^T v_d and bias feed-forward -R^T b; the allocator's saturation on the
///      previous tick stops the integral growing in that axis.
///   4. Allocation over the ready thrusters (a thruster not ready is excluded in this very
///      tick) through hf_alloc.h: Walsh (hf_walsh.h) or minimum power (hf_minpower.h) by
///      vessel->alloc_method (AUTO: Walsh when T has the structure),
///   5. and the thruster mapping (hf_thrmap.h): thrust, angle, shaft speed per thruster.
///   6. Depth (vessels with depth.enabled and vertical thrusters): an alpha-beta filter on the
///      measured depth, a classic PID (rate gain ki_N_m_s) to the guidance's depth reference,
///      heave force shared equally by the ready vertical thrusters within their limits.
///   7. Rate limits (hf_thrlim_t in hf_thrmap.h): every thruster's shaft speed and angle move
///      at most their rate times dt_s from the previous command (a thruster not ready drops to
///      zero at once); tau_achieved, the heave achieved and sat_dir are those of the limited
///      commands, so the EKF predicts and the integral stops with what is really commanded.
/// Until the EKF has a first valid measurement every command is zero (status.ready false).
/// Deterministic: the output is a function of the state and the inputs only (no clock, no
/// globals), so the same sequence of inputs gives the same outputs bit for bit.
#ifndef HF_CONTROLLER_H
#define HF_CONTROLLER_H

#include "hf_alloc.h"
#include "hf_ekf.h"
#include "hf_guidance.h"
#include "hf_minpower.h"
#include "hf_pid.h"
#include "hf_thrmap.h"
#include "hf_types.h"
#include "hf_vessel.h"
#include "hf_walsh.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Configuration. Fill with hf_controller_config_default(), then override.
typedef struct {
    hf_real_t dt_s;         ///< tick period, s (> 0); copied into the sub-configurations
    hf_pid_mode_t pid_mode; ///< HF_PID_WINDOWED (default, the paper's), CLASSIC or PD
    bool feedforward;       ///< add M R^T a_d + D R^T v_d to the PID demand (default on)
    /// Add -R^T b (the EKF's bias estimate, rotated into the body frame) to the demand:
    /// the DP observer's usual disturbance feed-forward. Default off: the paper counts on the
    /// windowed integral alone (and its simulation used no estimator at all).
    bool bias_feedforward;
    hf_ekf_config_t ekf;   ///< estimator tuning (its dt_s is overwritten by dt_s)
    hf_guid_config_t guid; ///< guidance limits (its dt_s is overwritten by dt_s)
    /// Allocation options (hf_alloc.h): minimum power (rudder mode, axis priority), Walsh. Its
    /// method is overwritten by vessel->alloc_method at init (the vessel file decides).
    hf_alloc_config_t alloc;
    /// |tau| clamp of the PID per axis (N, N, N m) and the bound on |F_I|. Default: the sum of
    /// the thrusters' contributions to each axis (an upper bound of the capacity).
    hf_real_t tau_max[HF_DOF];
    /// Depth filter time constant, s (>= 2 dt_s): alpha-beta gains for a critically damped
    /// tracking filter with this time constant. Default max(0.5 s, 2 dt_s). Checked and used
    /// only when the vessel has a depth loop (depth.enabled and a vertical thruster); any
    /// value, NaN included, is accepted otherwise.
    hf_real_t depth_filter_s;
} hf_controller_config_t;

/// One tick's input.
typedef struct {
    int64_t timestamp_us; ///< informational only (the core uses dt_s)
    /// Measured pose of the body origin (centre of gravity), earth frame: x_m, y_m, psi_rad.
    hf_real_t z[HF_DOF];
    bool z_valid;      ///< false: no position reference this tick
    hf_real_t depth_m; ///< measured depth, m (down positive)
    bool depth_valid;
    /// Optional sensors, each a new sample this tick (false = none; all false = the estimator
    /// uses position and heading only): a compass heading without a position fix, rad (the
    /// heading often comes faster than the fix); body velocity over ground (surge, sway), m/s;
    /// yaw rate, rad/s. Fused by the EKF on their own (hf_ekf_input_t aux_*).
    hf_real_t heading_rad;
    bool heading_valid;
    hf_real_t vel_body_m_s[2];
    bool vel_valid;
    hf_real_t yaw_rate_rad_s;
    bool yaw_rate_valid;
    /// Thruster readiness, a thruster mask (bit i = thruster index i); a thruster not ready gets
    /// zero thrust and is left out of the allocation in this tick.
    hf_thr_mask_t ready;
    /// Current azimuth / rudder angles (command frame), rad, for the mapping's reversal
    /// choice; used when angles_valid, else the last commanded angles are used.
    hf_real_t angle_rad[HF_MAX_THRUSTERS];
    bool angles_valid;
} hf_controller_input_t;

/// Counters (monotonic since init / reset).
typedef struct {
    uint32_t ticks;
    uint32_t meas_missing;  ///< ticks without a position measurement
    uint32_t meas_nan;      ///< non-finite measurements rejected
    uint32_t meas_gated;    ///< measurements rejected by the innovation gate
    uint32_t ekf_reinit;    ///< EKF re-initialisations on a persistent jump
    uint32_t pid_bad_input; ///< PID ticks rejected (non-finite error)
    /// ticks with an axis short of its demand by more than 1e-3 of tau_max (the controller's
    /// own test, the one behind sat_dir; not an allocator flag)
    uint32_t alloc_saturated;
    uint32_t alloc_infeasible;    ///< ticks with HF_ALLOC_FLAG_INFEASIBLE
    uint32_t alloc_underactuated; ///< ticks with HF_ALLOC_FLAG_UNDERACTUATED
    uint32_t alloc_bad_input;     ///< ticks with HF_ALLOC_FLAG_BAD_INPUT (zero thrust)
    uint32_t thr_clamped;         ///< ticks in which the mapping clamped a command
    uint32_t depth_missing;       ///< depth-loop ticks without a valid depth
    uint32_t ready_changes;       ///< ticks in which the readiness mask changed
    uint32_t thr_rate_limited;    ///< ticks in which a rate limit held a command back
} hf_controller_counters_t;

/// Status of one tick.
typedef struct {
    bool ready;                   ///< false until the EKF is initialised (commands zero)
    hf_ekf_output_t est;          ///< estimator output (LF pose, velocity, bias, ...)
    hf_guid_output_t ref;         ///< guidance reference of the controlled point
    hf_real_t eta_cp[HF_DOF];     ///< estimated pose of the controlled point, earth frame
    hf_real_t e_body[HF_DOF];     ///< control-point error in the body frame (eq. 14)
    hf_real_t tau_demand[HF_DOF]; ///< PID (+ feed-forward) demand, body frame, N, N, N m
    /// tau of the commands actually sent: the allocation's within the ratings, recomputed
    /// through T from the rate-limited commands when a rate limit held one back (the EKF
    /// predicts with it next tick)
    hf_real_t tau_achieved[HF_DOF];
    /// per axis: +1 / -1 when the achieved tau is short of the demand in that direction by more
    /// than 1e-3 of tau_max, else 0 (feeds the PID's conditional integration next tick; an axis
    /// short because of a rate limit counts as short)
    int8_t sat_dir[HF_DOF];
    hf_real_t f_i[HF_DOF]; ///< integral term F_I (eq. 16), N, N, N m
    bool window_edge;      ///< F_I changed this tick
    /// HF_ALLOC_FLAG_* of this tick's allocation (hf_alloc.h; the same bits as HF_MP_FLAG_*),
    /// exactly as the allocator set them
    uint32_t alloc_flags;
    bool walsh; ///< the Walsh allocator is in use
    /* depth loop */
    hf_real_t depth_est_m, depth_rate_m_s, heave_demand_N, heave_achieved_N, depth_f_i;
    hf_controller_counters_t count;
} hf_controller_status_t;

/// One tick's output.
typedef struct {
    hf_thrmap_output_t thr;  ///< commands for every thruster (vertical ones included)
    hf_real_t f[HF_MAX_GEN]; ///< generalised thrusts (hf_cfgmat_t column order), N
    hf_controller_status_t st;
} hf_controller_output_t;

/// Guidance request made before the first estimate, applied when the estimator starts.
typedef enum {
    HF_CTL_PENDING_NONE = 0,      ///< nothing requested
    HF_CTL_PENDING_SET_POINT = 1, ///< a DP set point (pending_sp)
    HF_CTL_PENDING_TRACK = 2      ///< a waypoint track (pending_wp, pending_n)
} hf_ctl_pending_t;

/// Controller state: every sub-module's state, no pointers. 26.7 kB in double, 14.1 kB in float
/// (the two allocators share a union inside hf_alloc_t).
typedef struct {
    hf_controller_config_t cfg;
    bool configured;
    hf_ekf_t ekf;
    hf_guid_t guid;
    hf_pid_t pid;
    hf_pid_t depth_pid;
    hf_alloc_t alloc;            ///< allocation and thruster mapping (alloc.method: which one)
    hf_alloc_output_t alloc_out; ///< its output workspace
    hf_thrlim_t lim;             ///< command rate limiter (speed and angle rates, hf_thrmap.h)
    /* vessel data used per tick */
    hf_real_t cp[2];
    hf_real_t mass[HF_DOF], damp[HF_DOF];
    uint32_t n_thr;
    bool depth_on;
    uint32_t n_vert;
    uint8_t vert_idx[HF_MAX_THRUSTERS];
    hf_real_t vert_fwd[HF_MAX_THRUSTERS], vert_rev[HF_MAX_THRUSTERS], vert_k[HF_MAX_THRUSTERS];
    /* tick-to-tick state */
    bool have_ref;
    hf_thr_mask_t last_ready;
    bool have_last_ready;
    hf_real_t tau_prev[HF_DOF];
    int8_t sat_prev[HF_DOF];
    int8_t depth_sat_prev;
    hf_real_t angle_cmd[HF_MAX_THRUSTERS];
    bool depth_init;
    hf_real_t depth_x, depth_v, depth_alpha, depth_beta;
    /* pending guidance requests (made before the first estimate) */
    hf_ctl_pending_t pending;
    hf_real_t pending_sp[HF_DOF];
    bool pending_depth_set;
    hf_real_t pending_depth;
    hf_waypoint_t pending_wp[HF_GUID_MAX_WP];
    uint32_t pending_n;
    hf_controller_counters_t count;
} hf_controller_t;

/// Defaults for a vessel: EKF and guidance from their *_config_default, allocation defaults
/// (hf_alloc_config_default) with method = vessel->alloc_method, WINDOWED PID, feed-forward on,
/// bias feed-forward = vessel->bias_feedforward (default false), tau_max from the thrusters.
/// HF_E_ARG on NULL.
hf_status_t hf_controller_config_default(hf_controller_config_t *cfg, const hf_vessel_t *vessel,
                                         hf_real_t dt_s);

/// Build every sub-module for the vessel (gains vessel->gains, depth vessel->depth, control
/// point, allocation method vessel->alloc_method with the options cfg->alloc). The vessel is
/// read here only (not kept). Returns the first error of a sub-module's init (HF_E_ARG,
/// HF_E_RANGE, HF_E_NOT_WALSH when alloc_method is WALSH and T has no Walsh structure, ...). On
/// error the controller commands zero thrust.
hf_status_t hf_controller_init(hf_controller_t *self, const hf_vessel_t *vessel,
                               const hf_controller_config_t *cfg);

/// Back to the state right after init: estimator, guidance, integrals and counters cleared.
void hf_controller_reset(hf_controller_t *self);

/// Use azimuth idx at the fixed angle angle_rad (command frame, rad; the angle its drive
/// reports) from the next tick: a stuck azimuth stays in the allocation as a fixed-direction
/// thruster with its thrust range (hf_alloc_set_fixed_angle), its commanded angle is that angle
/// (no slew limit), its speed is still rate-limited. Until hf_controller_release_angle or
/// hf_controller_reset. Errors of hf_alloc_set_fixed_angle (HF_E_CONFIG for a Walsh layout);
/// HF_E_ARG when not configured. Nothing changes on error.
hf_status_t hf_controller_set_fixed_angle(hf_controller_t *self, uint32_t idx, hf_real_t angle_rad);

/// Azimuth idx free again from the next tick. HF_E_ARG on NULL, not configured, a bad index.
hf_status_t hf_controller_release_angle(hf_controller_t *self, uint32_t idx);

/// DP set point of the controlled point (earth frame x_m, y_m, psi_rad). HF_E_ARG on NULL or
/// a non-finite value (the previous one is kept). Before the first estimate it is kept and
/// applied when the estimator starts (the guidance starts from the estimated pose).
hf_status_t hf_controller_set_point(hf_controller_t *self, const hf_real_t eta_sp[HF_DOF]);

/// Depth set point, m (DP mode; in TRACK the waypoints carry the depth). HF_E_ARG as above.
hf_status_t hf_controller_set_depth(hf_controller_t *self, hf_real_t z_m);

/// Waypoint track (see hf_guidance.h). HF_E_ARG / HF_E_CAPACITY as hf_guid_set_track.
hf_status_t hf_controller_set_track(hf_controller_t *self, const hf_waypoint_t *wp, uint32_t n);

/// One tick. Never fails; every command is finite and within its thruster's limits.
/// Cost (host, double, see docs/control.md for the measured figures): EKF ~4k multiply-adds,
/// allocation as the allocator's, the rest O(n_thrusters).
void hf_controller_step(hf_controller_t *self, const hf_controller_input_t *in,
                        hf_controller_output_t *out);

#ifdef __cplusplus
}
#endif
#endif
