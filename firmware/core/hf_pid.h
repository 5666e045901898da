/// @file hf_pid.h
/// PD with the windowed anti-windup integral of [DP-tanker] (eq. 14-16), and the plain PID of
/// eq. 15 with clamping anti-windup for comparison. Per axis, up to HF_PID_MAX_AXES axes
/// (surge, sway, yaw for the horizontal plane; one axis for the ROV's depth loop).
///
/// Windowed integral (eq. 16): F_I = 0 at t = 0; at every window edge t = n T_I,
///     F_I <- F_I + (K_I / T_I) * integral_{t - T_I}^{t} e dt
/// and F_I is constant in between. The integral is the rectangle sum of the error samples of the
/// window times dt (the controller is sampled; the window holds round(T_I / dt) ticks).
///
/// Plain PID (eq. 15) here means the continuous counterpart of the same integral action:
///     F_I = (K_I / T_I) * integral_0^t e dt,   |F_I| <= fi_max (clamping anti-windup).
/// With T_I the same, both have the same long-run integral gain, so they compare fairly.
///
/// Beyond the paper, conditional integration: the caller passes, per axis, the direction in which
/// the allocator saturated on the previous tick (+1: the achieved force fell short of a positive
/// demand, -1: of a negative one, 0: not saturated). An error sample that would push F_I further
/// in the saturated direction is not accumulated, and a window-edge increment in the saturated
/// direction is dropped; F_I itself is held (never reset), and samples and increments that
/// unwind it are still applied. See docs/control.md.
#ifndef HF_PID_H
#define HF_PID_H

#include "hf_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Maximum number of axes of one controller instance.
#define HF_PID_MAX_AXES 3
#if HF_PID_MAX_AXES < HF_DOF
#error "HF_PID_MAX_AXES must cover the horizontal DOFs"
#endif

/// Integral law.
typedef enum {
    HF_PID_WINDOWED = 0, ///< [DP-tanker] eq. 16: staircase F_I updated at t = n T_I
    HF_PID_CLASSIC = 1,  ///< [DP-tanker] eq. 15: continuous integral, clamped to +-fi_max
    HF_PID_PD = 2        ///< no integral action (F_I = 0)
} hf_pid_mode_t;

/// Configuration (copied into the state by hf_pid_init).
typedef struct {
    uint32_t n_axes; ///< 1..HF_PID_MAX_AXES
    hf_pid_mode_t mode;
    hf_real_t dt_s;                ///< tick period, s (> 0)
    hf_real_t ti_s;                ///< integral window T_I, s (>= dt_s); also scales CLASSIC
    hf_real_t kp[HF_PID_MAX_AXES]; ///< N/m or N m/rad (>= 0)
    hf_real_t kd[HF_PID_MAX_AXES]; ///< N s/m or N m s/rad (>= 0)
    hf_real_t ki[HF_PID_MAX_AXES]; ///< N/m or N m/rad (>= 0): F_I rate is ki/ti per unit error
    /// Bound on |F_I| per axis, N or N m (> 0; use the axis' force capacity). Both modes clamp.
    hf_real_t fi_max[HF_PID_MAX_AXES];
    /// Bound on |tau| per axis, N or N m (> 0). The output is clamped to it so that a huge
    /// error never produces a non-finite or absurd demand.
    hf_real_t tau_max[HF_PID_MAX_AXES];
} hf_pid_config_t;

/// One tick's input. Errors are eq. 14, e = eta_d - eta, already in the body frame (see
/// hf_pid_cp_error). A non-finite e or e_dot on any axis makes the whole tick invalid: the
/// previous output is held, nothing is integrated, and n_bad_input is counted.
typedef struct {
    hf_real_t e[HF_PID_MAX_AXES];     ///< m or rad
    hf_real_t e_dot[HF_PID_MAX_AXES]; ///< m/s or rad/s
    int8_t sat_dir[HF_PID_MAX_AXES];  ///< -1, 0, +1: allocator saturation on the previous tick
} hf_pid_input_t;

/// One tick's output.
typedef struct {
    hf_real_t tau[HF_PID_MAX_AXES]; ///< Kp e + Kd e_dot + F_I, clamped to +-tau_max
    hf_real_t f_i[HF_PID_MAX_AXES]; ///< the integral term F_I after this tick
    bool window_edge;               ///< true on the tick where F_I was updated (WINDOWED)
} hf_pid_output_t;

/// State. Caller-owned; no pointers inside.
typedef struct {
    hf_pid_config_t cfg;
    uint32_t window_ticks;              ///< round(ti_s / dt_s) (>= 1)
    uint32_t tick_in_window;            ///< ticks accumulated in the current window
    hf_real_t win_sum[HF_PID_MAX_AXES]; ///< sum of e * dt over the current window (m s)
    hf_real_t win_lim[HF_PID_MAX_AXES]; ///< |win_sum| bound: 2 fi_max ti / ki
    hf_real_t f_i[HF_PID_MAX_AXES];
    hf_real_t last_tau[HF_PID_MAX_AXES];
    uint32_t n_bad_input; ///< ticks rejected for a non-finite input
    uint32_t n_sat_held;  ///< samples or increments dropped by conditional integration
    uint32_t n_windows;   ///< window edges passed since reset
} hf_pid_t;

/// Check and copy the configuration, then reset. HF_E_ARG for NULL, n_axes out of range or a
/// non-finite value; HF_E_RANGE for a negative gain, dt_s <= 0, ti_s < dt_s, or a bound <= 0.
/// On error the state is left unusable (window_ticks = 0) and hf_pid_step outputs zeros.
hf_status_t hf_pid_init(hf_pid_t *self, const hf_pid_config_t *cfg);

/// Zero F_I, the window and the counters (t = 0 of eq. 16).
void hf_pid_reset(hf_pid_t *self);

/// One tick (eq. 16 or 15). Never fails; output always finite and within +-tau_max.
/// Cost: O(n_axes), no loops beyond that.
void hf_pid_step(hf_pid_t *self, const hf_pid_input_t *in, hf_pid_output_t *out);

/// Input of hf_pid_cp_error: the reference and the estimate of one tick.
typedef struct {
    hf_real_t eta_d[HF_DOF];     ///< desired control-point pose, earth frame: x_m, y_m, psi_rad
    hf_real_t eta_d_dot[HF_DOF]; ///< its rate, earth frame: m/s, m/s, rad/s
    hf_real_t eta[HF_DOF];       ///< the vessel's (centre of gravity) pose, earth frame
    hf_real_t nu[HF_DOF];        ///< body velocity: u m/s, v m/s, r rad/s
    hf_real_t cp_m[2];           ///< control point in the body frame: x_m, y_m
} hf_pid_cp_input_t;

/// Eq. 14 at a control point, rotated into the body frame, into the PID's input:
/// out->e = [R^T (p_d - p_cp), wrap(psi_d - psi)]; out->e_dot = [R^T p_d_dot - (u - r y_cp,
/// v + r x_cp), r_d - r] (the rotation of the error itself is neglected, as is usual at DP
/// speeds). Axes 0..2 of e and e_dot are written; out->sat_dir is left alone.
/// NaN in gives NaN out (hf_pid_step then rejects the tick). Cost: one sin/cos pair.
void hf_pid_cp_error(const hf_pid_cp_input_t *in, hf_pid_input_t *out);

#ifdef __cplusplus
}
#endif
#endif
