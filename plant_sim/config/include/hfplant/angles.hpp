/// @file angles.hpp
/// Angle constants and wrapping of the plant simulator (its own; the plant shares no code with
/// the firmware it judges).
#pragma once

#include <cmath>

namespace hfplant
{

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
constexpr double kDegToRad = kPi / 180.0; ///< degrees -> radians (file edge only)

/// Wrap an angle to [-pi, pi). Finite input gives finite output; NaN and inf give NaN.
/// Cost: one fmod.
inline double wrap_pi(double a_rad)
{
    double w = std::fmod(a_rad + kPi, kTwoPi);
    if (w < 0.0) {
        w += kTwoPi;
    }
    // fmod can return exactly 2 pi - 0 after the += for tiny negative w; keep [-pi, pi)
    return w >= kTwoPi ? -kPi : w - kPi;
}

} // namespace hfplant
