/// @file hf_guidance.h
/// Guidance: the desired pose (and its rates) of the controlled point, every tick.
///
/// Two modes:
///  - DP (station keeping, [DP-tanker]): a set point [x, y, psi] in the earth frame. Set-point
///    jumps go through a rate-limited 2nd-order reference model per axis,
///        a = w^2 (target - eta_r) - 2 zeta w v_r,
///    with the acceleration and velocity clamped in the body frame of the reference heading to
///    the vessel's max_accel / max_speed, and the acceleration's rate of change clamped to
///    jerk_max (so the feed-forward M a_d ramps too): a jump never reaches the demand as a
///    step (no thrust spike).
///  - TRACK (ROV track keeping, [ROV-Walsh]): waypoints (x, y, psi, z). Leg k runs in a straight
///    line from where the previous leg ended (the start: the reference pose when the track is
///    set) to waypoint k, at waypoint k's heading. The heading changes at the waypoints: at the
///    start of leg k the guidance holds the position while the heading reference turns to psi_k
///    (rate-limited reference model), and the leg starts when the vessel is within
///    accept_radius_m of that point and within accept_heading_rad of psi_k. On the leg the
///    reference point moves with a trapezoidal speed profile whose cruise speed and
///    acceleration are the largest the body limits allow in the leg's direction relative to
///    the heading (so a crab-wise leg is flown at the sway limit), and stops at the waypoint.
///    With the paper's track every leg happens to be flown forward. After the last waypoint
///    the guidance holds it (DP on the reference model).
/// Depth (the ROV's vertical subsystem): a 1-D rate-limited reference model towards the depth
/// of the waypoint of the current leg (TRACK) or the depth set point (DP).
#ifndef HF_GUIDANCE_H
#define HF_GUIDANCE_H

#include "hf_types.h"
#include "hf_vessel.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Waypoint capacity.
#define HF_GUID_MAX_WP 32

/// One waypoint of a track.
typedef struct {
    hf_real_t x_m, y_m; ///< earth frame (north, east), m
    hf_real_t psi_rad;  ///< heading to take at this waypoint, rad
    hf_real_t z_m;      ///< depth on the leg towards this waypoint, m (down positive)
    /// Largest speed along the leg towards this waypoint, m/s (>= 0, finite); 0 = the
    /// vessel's limits alone (a speed above them is clamped to them).
    hf_real_t speed_m_s;
} hf_waypoint_t;

/// Configuration.
typedef struct {
    hf_real_t dt_s;               ///< tick period, s (> 0)
    hf_real_t v_max[HF_DOF];      ///< body limits: surge, sway m/s; yaw rad/s (> 0)
    hf_real_t a_max[HF_DOF];      ///< body limits: m/s^2, m/s^2, rad/s^2 (> 0)
    hf_real_t omega[HF_DOF];      ///< reference-model natural frequency per axis, rad/s (> 0)
    hf_real_t zeta[HF_DOF];       ///< reference-model damping (> 0; 1 = critical)
    hf_real_t depth_v_max;        ///< m/s (> 0)
    hf_real_t depth_a_max;        ///< m/s^2 (> 0)
    hf_real_t depth_omega;        ///< rad/s (> 0)
    hf_real_t accept_radius_m;    ///< waypoint acceptance radius, m (> 0)
    hf_real_t accept_heading_rad; ///< heading acceptance at a waypoint, rad (> 0)
    /// Jerk limit of the DP reference model per earth-frame axis: m/s^3, m/s^3, rad/s^3
    /// (>= 0; 0 = none). The reference acceleration (the feed-forward M a_d) then ramps instead
    /// of stepping when a set point jumps. Default 10 omega a_max: a_max is reached in
    /// 0.1 / omega, a tenth of the model's time constant.
    hf_real_t jerk_max[HF_DOF];
} hf_guid_config_t;

/// Mode.
typedef enum { HF_GUID_DP = 0, HF_GUID_TRACK = 1 } hf_guid_mode_t;

/// Track phase.
typedef enum {
    HF_GUID_HOLD = 0,    ///< DP, or the track is finished
    HF_GUID_TRANSIT = 1, ///< moving along a leg
    HF_GUID_TURN = 2     ///< at the start of a leg, turning to the leg's heading
} hf_guid_phase_t;

/// One tick's input: the estimated pose of the controlled point (earth frame) and depth.
/// Non-finite values are tolerated (the waypoint is then simply not accepted this tick).
typedef struct {
    hf_real_t eta[HF_DOF]; ///< x_m, y_m, psi_rad of the controlled point
    hf_real_t z_m;         ///< depth, m
} hf_guid_input_t;

/// One tick's output: the reference. Always finite.
typedef struct {
    hf_real_t eta_d[HF_DOF];      ///< desired pose, earth frame (psi in [-pi, pi))
    hf_real_t eta_d_dot[HF_DOF];  ///< its rate, earth frame
    hf_real_t eta_d_ddot[HF_DOF]; ///< its acceleration, earth frame (for feed-forward)
    hf_real_t z_d, z_d_dot;       ///< depth reference, m and m/s
    hf_guid_mode_t mode;
    hf_guid_phase_t phase;
    uint32_t leg; ///< TRACK: index of the waypoint being approached
    bool track_done;
} hf_guid_output_t;

/// State. Caller-owned.
typedef struct {
    hf_guid_config_t cfg;
    bool configured;
    hf_guid_mode_t mode;
    hf_guid_phase_t phase;
    /* reference-model state (earth frame) */
    hf_real_t eta_r[HF_DOF], v_r[HF_DOF], a_r[HF_DOF];
    hf_real_t target[HF_DOF];
    hf_real_t z_r, zv_r, z_target;
    /* track */
    hf_waypoint_t wp[HF_GUID_MAX_WP];
    uint32_t n_wp, leg;
    hf_real_t leg_start[2], leg_dir[2], leg_len, s, s_dot, leg_speed, leg_accel;
    bool track_done;
    uint32_t n_bad_input; ///< set-point / waypoint calls refused (non-finite values)
} hf_guid_t;

/// Defaults from the vessel: v_max, a_max from max_speed, max_accel; omega per axis
/// min(sqrt(kp/m) (the closed loop's bandwidth), 2 a_max / v_max (so the model can brake
/// within a_max from v_max)); zeta 1; depth limits from depth.max_speed_m_s (0.3 m/s if 0),
/// depth_a_max = 0.1 m/s^2, depth_omega from the depth loop (sqrt(kp/m)) likewise bounded;
/// accept_radius 0.5 m (1 % of the length if larger), accept_heading 5 deg, jerk_max
/// 10 omega a_max per axis. HF_E_ARG on NULL.
hf_status_t hf_guid_config_default(hf_guid_config_t *cfg, const hf_vessel_t *vessel,
                                   hf_real_t dt_s);

/// Validate (HF_E_ARG: NULL or non-finite; HF_E_RANGE: a value <= 0, a jerk_max < 0) and copy; DP
/// mode with the reference at the origin until hf_guid_reset.
hf_status_t hf_guid_init(hf_guid_t *self, const hf_guid_config_t *cfg);

/// Start the reference at rest at the given pose and depth, DP mode, set point = that pose.
/// Non-finite values are replaced by 0.
void hf_guid_reset(hf_guid_t *self, const hf_real_t eta0[HF_DOF], hf_real_t z0_m);

/// DP: new set point (earth frame); the reference model moves there at the vessel's limits.
/// Leaves TRACK mode. HF_E_ARG on a non-finite value (the old set point is kept, counted).
hf_status_t hf_guid_set_point(hf_guid_t *self, const hf_real_t eta_sp[HF_DOF]);

/// DP: new depth set point, m. HF_E_ARG on a non-finite value.
hf_status_t hf_guid_set_depth(hf_guid_t *self, hf_real_t z_m);

/// TRACK: copy n waypoints (1..HF_GUID_MAX_WP) and start the first leg from the current
/// reference position. HF_E_ARG on NULL / non-finite, HF_E_CAPACITY for n too large.
hf_status_t hf_guid_set_track(hf_guid_t *self, const hf_waypoint_t *wp, uint32_t n);

/// One tick. Never fails. Cost: a few sin/cos, no loops over waypoints.
void hf_guid_step(hf_guid_t *self, const hf_guid_input_t *in, hf_guid_output_t *out);

#ifdef __cplusplus
}
#endif
#endif
