/// @file thruster.hpp
/// Thruster dynamics: shaft speed with an acceleration limit, first-order thrust lag, azimuth /
/// rudder slew limit with the force along the ACTUAL angle while it turns, and failures.
#pragma once

#include "hfplant/plant.hpp"
#include "hfplant/vessel_file.hpp"

namespace hfplant
{

/// One thruster. Thrust is k n|n| (n the shaft speed, rev/s) clamped to the rating, lagged by
/// time_const_s; the angle moves toward its command at angle_rate_rad_s (full-rotation
/// azimuths take the shorter way round; sector azimuths and rudders move inside their limits).
class Thruster
{
  public:
    /// An idle tunnel thruster with zero rating (placeholder).
    Thruster() = default;
    /// At rest, angle 0 (clamped into the sector), healthy. cfg must be valid (the vessel
    /// file reader, vessel_file.hpp, checks it).
    explicit Thruster(const ThrusterConfig &cfg);
    /// New command (see ThrusterCommand for NaN handling). Ignored while StuckCommand.
    void command(const ThrusterCommand &c);
    /// Inject a failure (replaces any present one); value as for Plant::inject_failure.
    void fail(FailureMode mode, double value);
    /// Healthy again; the latest command applies.
    void clear();
    /// Advance by dt (> 0): exact for the rate limits and the exponential lag.
    void step(double dt);
    /// Body-frame force and moment of the present actual thrust and angle: X, Y, Z, N.
    Force4 force() const;
    /// Reported and true values, fault flags (see ThrusterFeedback).
    ThrusterFeedback feedback() const;
    /// The configuration it was built from.
    const ThrusterConfig &cfg() const
    {
        return cfg_;
    }
    /// Actual thrust direction in the body frame (direction_rad + angle), rad.
    double direction() const;

  private:
    bool full_rotation() const;
    ThrusterConfig cfg_{};
    // command
    double n_cmd_ = 0.0, a_cmd_ = 0.0;
    ThrusterCommand last_cmd_{};
    // state
    double n_ = 0.0, thrust_ = 0.0, angle_ = 0.0;
    FailureMode fail_ = FailureMode::None;
    double stuck_angle_ = 0.0, derate_ = 1.0;
    ThrusterFeedback frozen_{};
    bool saturated_ = false, bad_ = false;
    uint64_t bad_count_ = 0;
};

} // namespace hfplant
