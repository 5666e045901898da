/// @file hf_vessel.h
/// The vessel description the core works from: thrusters, geometry, limits, power groups,
/// controller gains and estimator tuning. Filled by the port layer from a vessel file
/// (config/vessels/*.toml, see docs/vessel-file.md) or, on a microcontroller, by a const
/// initialiser. All units SI, angles in radians, body frame x forward, y starboard, z down.
#ifndef HF_VESSEL_H
#define HF_VESSEL_H

#include "hf_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Sizes of the name buffers below (bytes, NUL included).
enum {
    HF_THRUSTER_NAME_CAP = 24, ///< hf_thruster_cfg_t.name: labels of up to 23 characters
    HF_VESSEL_NAME_CAP = 32    ///< hf_vessel_t.name: up to 31 characters
};

/// Thruster types.
typedef enum {
    HF_THR_TUNNEL = 0,      ///< fixed axis (usually sideways), reversible; one generalised thrust
    HF_THR_FIXED = 1,       ///< fixed axis propeller at any horizontal angle (ROV X layout)
    HF_THR_AZIMUTH = 2,     ///< rotatable; two generalised thrusts (fx, fy)
    HF_THR_MAIN_RUDDER = 3, ///< main propeller with rudder: a virtual azimuth limited to +-rudder
    HF_THR_VERTICAL = 4,    ///< vertical (heave) thruster, +thrust along +z (down); not in T
    HF_THR_TYPE_COUNT = 5
} hf_thruster_type_t;

/// One thruster. Positions are relative to the body origin (the centre of gravity).
typedef struct {
    int32_t id; ///< user id, unique on the vessel (the paper's No.1..No.6)
    hf_thruster_type_t type;
    char name[HF_THRUSTER_NAME_CAP]; ///< NUL-terminated label for tools
    hf_real_t x_m, y_m, z_m;         ///< position in the body frame, m
    /// TUNNEL/FIXED: direction of positive thrust from +x towards +y, rad.
    /// AZIMUTH/MAIN_RUDDER: the angle of a zero command (normally 0 = pushing forward).
    hf_real_t direction_rad;
    hf_real_t max_fwd_N; ///< largest thrust at positive shaft speed, N (> 0)
    hf_real_t max_rev_N; ///< largest thrust magnitude at negative speed, N (>= 0, 0 = none)
    /// Thrust-speed coefficient: thrust = k * n * |n|, n in rev/s (bollard pull), N s^2. > 0.
    hf_real_t k_thrust_N_s2;
    hf_real_t angle_min_rad;    ///< AZIMUTH sector / MAIN_RUDDER rudder limit (lower), rad
    hf_real_t angle_max_rad;    ///< upper limit, rad (azimuth with full rotation: -pi .. pi)
    hf_real_t angle_rate_rad_s; ///< azimuth slew / rudder rate, rad/s (> 0 where it applies)
    hf_real_t speed_rate_rps_s; ///< shaft acceleration limit, rev/s^2 (> 0)
    hf_real_t time_const_s;     ///< first-order thrust lag, s (>= 0; the plant uses it)
    int32_t power_group;        ///< thrusters sharing a switchboard/bus fail together
} hf_thruster_cfg_t;

/// Allocation method preference for the horizontal plane.
typedef enum {
    HF_ALLOC_AUTO = 0, ///< Walsh when T has the structure, minimum-power otherwise
    HF_ALLOC_WALSH = 1,
    HF_ALLOC_MINPOWER = 2
} hf_alloc_method_t;

/// PD + windowed integral gains per horizontal axis ([DP-tanker] eq. 16), SI units:
/// kp in N/m, N/m, N m/rad; kd in N s/m, N s/m, N m s/rad; ki in N/m, N/m, N m/rad
/// (F_I grows by ki/ti times the window integral of e, i.e. by ki times the window mean of e).
typedef struct {
    hf_real_t kp[HF_DOF];
    hf_real_t kd[HF_DOF];
    hf_real_t ki[HF_DOF];
    hf_real_t ti_s; ///< integral window T_I, s (> 0)
} hf_gains_t;

/// Heave (depth) loop for vessels with vertical thrusters (the ROV's first subsystem).
typedef struct {
    bool enabled;
    hf_real_t kp_N_m, kd_N_s_m, ki_N_m_s;
    hf_real_t mass_kg;       ///< heave mass incl. added mass, kg
    hf_real_t damp_N_s_m;    ///< linear heave damping, N s/m
    hf_real_t max_speed_m_s; ///< reference-model speed limit, m/s
} hf_depth_cfg_t;

/// The whole vessel.
typedef struct {
    char name[HF_VESSEL_NAME_CAP]; ///< NUL-terminated vessel name
    uint32_t n_thrusters;
    hf_thruster_cfg_t thr[HF_MAX_THRUSTERS];
    hf_alloc_method_t alloc_method;

    hf_real_t length_m;           ///< length overall, m
    hf_real_t control_point_m[2]; ///< body x, y of the controlled point (BLS, centre), m
    hf_real_t mass_diag[HF_DOF];  ///< diag(M_RB + A(0)): kg, kg, kg m^2
    hf_real_t damp_lin[HF_DOF];   ///< diag(D(0)): N s/m, N s/m, N m s/rad
    hf_real_t max_speed[HF_DOF];  ///< guidance limits: surge, sway m/s; yaw rad/s
    hf_real_t max_accel[HF_DOF];  ///< guidance limits: m/s^2, m/s^2, rad/s^2
    hf_gains_t gains;
    hf_depth_cfg_t depth;
    hf_real_t wave_peak_period_s; ///< EKF wave-model tuning, s (> 0)
    hf_real_t wave_damping;       ///< EKF wave-model relative damping zeta (0..1)
    /// EKF measurement noise std (x m, y m, psi rad), > 0; 0 = hf_ekf_config_default's
    /// default for that axis. File: [estimator] meas_std = [m, m, deg] (optional).
    hf_real_t meas_std[HF_DOF];
    /// EKF expected std of the wave-frequency motion (x m, y m, psi rad), > 0; 0 = default.
    /// File: [estimator] wave_std = [m, m, deg] (optional).
    hf_real_t wave_std[HF_DOF];
    /// Controller bias feed-forward -R^T b (hf_controller_config_t.bias_feedforward).
    /// File: [control] bias_feedforward (optional, default false).
    bool bias_feedforward;
} hf_vessel_t;

/// Name of a thruster type as written in vessel files ("tunnel", "fixed", "azimuth",
/// "main_rudder", "vertical"); "?" for an unknown value.
const char *hf_thruster_type_str(hf_thruster_type_t t);

#ifdef __cplusplus
}
#endif
#endif
