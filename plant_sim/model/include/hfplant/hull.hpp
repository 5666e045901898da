/// @file hull.hpp
/// Hull models: the tanker's 3-DOF low-frequency equations ([DP-tanker] eq. 1-12) and the ROV's
/// 4-DOF model, as right-hand sides for the integrator. Exposed for the physics tests.
#pragma once

#include "hfplant/plant.hpp"
#include "hfplant/vessel_data.hpp"

#include <array>

namespace hfplant
{

/// Integrated state: x, y, z, psi, u, v, w, r (z and w stay 0 for the tanker).
using StateVec = std::array<double, 8>;

/// Cross-flow drag integrals of [DP-tanker] eq. 10-11 without the factor 1/2 rho T C_y(pi/2):
///   I2 = int_{-L/2}^{L/2} [(v + x r)|v + x r| - v|v|] dx,
///   I6 = int_{-L/2}^{L/2} x [(v + x r)|v + x r| - v|v|] dx,
/// with the kinematic sign v + x r (a point at x forward moves sideways at v + x r when the
/// vessel yaws at r; the paper prints v_r - r x for an x axis pointing aft). Exact: the
/// integrands are piecewise polynomials of degree 2 and 3, split where v + x r = 0 and each
/// piece integrated by 2-point Gauss-Legendre. Cost: ~20 flops. NaN in, NaN out.
void crossflow_integrals(double v_r, double r, double length_m, double &i2, double &i6);

/// Environmental and hull loads at a state (body frame, [X, Y, Z, N]).
struct HullLoads {
    Force4 current{};        ///< eq. 7-11 (tanker) / quadratic damping (ROV), relative flow
    Force4 wind{};           ///< eq. 12
    Force4 linear_damping{}; ///< -D(0) nu_r
    Force4 coriolis{};       ///< -C_RB(nu) nu - C_A(nu_r) nu_r + M_A nu_c'
};

/// Current velocity in the body frame (u_c, v_c) for heading psi; speed >= 0, from_rad as in
/// Environment.
void current_body(double speed, double from_rad, double psi, double &uc, double &vc);

/// Tanker 3 DOF. nu' = M^-1 (tau - C_RB(nu) nu - C_A(nu_r) nu_r - D(0) nu_r - dNL(nu_r)
///                           + tau_wind + tau_wave2 + M_A nu_c')   (eq. 2; see plant-model.md)
class TankerModel
{
  public:
    /// Unusable placeholder (zero mass); construct from TankerParams.
    TankerModel() = default;
    explicit TankerModel(const TankerParams &p); ///< throws Error if M is not positive definite
    /// Time derivative of the state. tau = thrust + wave2 (body, X Y - N), env for current and
    /// wind. loads (may be NULL) receives the environmental loads at this state.
    StateVec deriv(const StateVec &s, const Force4 &tau, const Environment &env,
                   HullLoads *loads) const;
    /// Kinetic energy 1/2 nu^T M nu, J (M = M_RB + A(0)).
    double kinetic_energy(const StateVec &s) const;
    /// Wind load alone (eq. 12) for a body velocity and heading.
    Force4 wind_load(double u, double v, double psi, const Environment &env) const;
    /// The parameters it was built from.
    const TankerParams &params() const
    {
        return p_;
    }

  private:
    TankerParams p_{};
    double minv_[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    double m_[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
};

/// ROV 4 DOF (surge, sway, heave, yaw), diagonal mass, linear + quadratic damping on the
/// velocity relative to the water, Munk/Coriolis terms of the horizontal plane, net buoyancy.
class RovModel
{
  public:
    /// Unusable placeholder (zero mass); construct from RovParams.
    RovModel() = default;
    explicit RovModel(const RovParams &p); ///< throws Error on non-positive masses
    /// Time derivative of the state; tau = thrust (X, Y, Z, N), env for the current (the ROV has
    /// no wind or wave loads). loads (may be NULL) receives the hull loads. Cost ~50 flops.
    StateVec deriv(const StateVec &s, const Force4 &tau, const Environment &env,
                   HullLoads *loads) const;
    /// Kinetic energy 1/2 sum m_i nu_i^2, J (mass incl. added mass).
    double kinetic_energy(const StateVec &s) const;
    /// The parameters it was built from.
    const RovParams &params() const
    {
        return p_;
    }

  private:
    RovParams p_{};
    double m_[4] = {0, 0, 0, 0};
};

} // namespace hfplant
