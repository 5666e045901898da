/// @file vessel_data.hpp
/// The plant's view of a vessel file: the vessel and its thrusters (the plant's own reader,
/// hfplant/vessel_file.hpp) and the [plant.*] sections that only the plant reads.
/// Every number is SI with angles in radians (the file uses degrees at the edge); each field's
/// meaning, source and rationale are in docs/plant-model.md and next to the value in the file.
#pragma once

#include "hfplant/plant.hpp"
#include "hfplant/vessel_file.hpp"

#include <string>
#include <vector>

namespace hfplant
{

/// Force/moment coefficients against the angle of attack gamma in [0, pi] (0 = relative flow
/// from ahead, pi/2 = from starboard, [DP-tanker] eq. 9), linear interpolation. Port side by
/// symmetry: C_X(-g) = C_X(g), C_Y(-g) = -C_Y(g), C_N(-g) = -C_N(g). Sign convention of
/// [DP-tanker] eq. 12: the load on the hull is -1/2 rho V^2 [A_x C_X, A_y C_Y, A_y L C_N], so a
/// drag-like C_X(0) > 0 pushes the hull aft in a head flow.
struct CoeffTable {
    std::vector<double> gamma_rad; ///< strictly increasing, from 0 to pi
    std::vector<double> cx, cy, cn;
    /// Evaluate at any finite gamma (wrapped to [-pi, pi), symmetry applied). Cost O(log n).
    void eval(double gamma_rad_in, double &cx_out, double &cy_out, double &cn_out) const;
};

/// Tanker 3 DOF hull ([DP-tanker] eq. 2-12). SNAME signs: added-mass and damping derivatives are
/// negative numbers.
struct TankerParams {
    double rho_water_kg_m3 = 1025.0;
    double rho_air_kg_m3 = 1.226;
    double length_m = 0.0, beam_m = 0.0, draft_m = 0.0;
    double mass_kg = 0.0;
    double xg_m = 0.0;     ///< x of the CG from the body origin, m (eq. 3-4)
    double iz_kg_m2 = 0.0; ///< rigid-body yaw inertia about the body origin
    double x_udot = 0.0, y_vdot = 0.0, y_rdot = 0.0, n_rdot = 0.0; ///< A(0) (eq. 3)
    double x_u = 0.0, y_v = 0.0, y_r = 0.0, n_v = 0.0, n_r = 0.0;  ///< D(0) (eq. 6)
    CoeffTable current;                        ///< eq. 7 (areas B T, L T, L^2 T)
    double cy_crossflow = 0.0;                 ///< C_y(pi/2) of the cross-flow integrals eq. 10-11
    CoeffTable wind;                           ///< eq. 12
    double wind_af_m2 = 0.0, wind_as_m2 = 0.0; ///< frontal and side windage areas
};

/// ROV 4 DOF hull (surge, sway, heave, yaw); diagonal model, see docs/plant-model.md.
struct RovParams {
    double rho_water_kg_m3 = 1025.0;
    double mass_kg = 0.0, iz_kg_m2 = 0.0;
    double x_udot = 0.0, y_vdot = 0.0, z_wdot = 0.0, n_rdot = 0.0; ///< added mass (< 0)
    double x_u = 0.0, y_v = 0.0, z_w = 0.0, n_r = 0.0;             ///< linear damping (< 0)
    double x_uu = 0.0, y_vv = 0.0, z_ww = 0.0, n_rr = 0.0;         ///< quadratic (< 0)
    double net_buoyancy_N = 0.0; ///< buoyancy minus weight, N (> 0: floats up, i.e. -z)
};

/// Mean wave drift coefficients and the plant QTF ([DP-tanker] eq. 13), separable in heading:
/// D_i(omega, psi_r) = h_i(psi_r) d_i(omega), psi_r = angle of wave propagation relative to
/// the bow (the paper's beta_wave - psi). QTF_i(w_j, w_k) = h_i (d_i(w_j) + d_i(w_k)) / 2 *
/// sinc(dk L_q / 2) * exp(i dw tau_q), dk = (w_j^2 - w_k^2)/g, dw = w_j - w_k.
struct DriftParams {
    std::vector<double> omega_rad_s;                ///< increasing
    std::vector<double> dx_N_m2, dy_N_m2, dn_Nm_m2; ///< d_i(omega) per unit amplitude^2
    std::vector<double> psi_rad; ///< heading table, 0..pi (symmetric as CoeffTable)
    std::vector<double> hx, hy, hn;
    double qtf_length_m = 0.0; ///< L_q, envelope averaging length (0 = Newman-like real part)
    double qtf_lag_s = 0.0;    ///< tau_q, phase lag of the force behind the wave group
};

/// 1st-order wave-frequency motion model (per unit wave amplitude), see docs/plant-model.md.
struct RaoParams {
    double length_m = 0.0, beam_m = 0.0; ///< averaging lengths (waterline length, beam)
    double draft_m = 0.0;                ///< depth decay e^{-k d}
    double yaw_gain = 0.0;               ///< yaw amplitude per (k A), rad / rad
};

/// Sensor suite (GNSS/heading/rates for the tanker of [DP-tanker], USBL/compass/DVL/depth for
/// the ROV of [ROV-Walsh]).
struct SensorParams {
    double antenna_m[3] = {0.0, 0.0, 0.0}; ///< position antenna / transponder, body frame, m
    double pos_rate_hz = 1.0, heading_rate_hz = 10.0; ///< sample rates (others at heading rate)
    double pos_sigma_m = 0.0;                         ///< white noise per axis, m
    double pos_gm_sigma_m = 0.0;      ///< first-order Gauss-Markov (multipath) sigma, m
    double pos_gm_tau_s = 60.0;       ///< its correlation time, s
    double pos_dropout_rate_hz = 0.0; ///< mean rate of random position dropouts, 1/s
    double pos_dropout_mean_s = 0.0;  ///< mean dropout length, s
    double heading_sigma_rad = 0.0, yaw_rate_sigma_rad_s = 0.0;
    double vel_sigma_m_s = 0.0, depth_sigma_m = 0.0, wind_sigma_m_s = 0.0;
    bool has_vel = true, has_depth = false, has_wind = false;
};

/// Everything the plant needs about one vessel.
struct VesselData {
    std::string source; ///< file name, for messages
    VesselKind kind = VesselKind::Tanker3;
    VesselFile vessel;   ///< thrusters, geometry, control point (load_vessel_file)
    TankerParams tanker; ///< kind == Tanker3
    RovParams rov;       ///< kind == Rov4
    DriftParams drift;   ///< slow drift (tanker; ROV: zero coefficients allowed)
    RaoParams rao;
    SensorParams sensors;
};

/// Parse a vessel file into VesselData and check every value (finite, physical range).
/// Throws Error("file:line: plant.x.key: what is wrong").
VesselData load_vessel_data(const std::string &path);

/// Check a VesselData built in code (same rules as the loader). Throws Error.
void validate(const VesselData &d);

} // namespace hfplant
