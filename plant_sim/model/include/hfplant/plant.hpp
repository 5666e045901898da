/// @file plant.hpp
/// Public API of the holdfast plant physics library `hf_plant_model` (C++17).
///
/// One Plant object simulates one vessel: the shuttle tanker of [DP-tanker] in 3 DOF (surge, sway,
/// yaw; eq. 1-13) or the ROV "Ukwial" of [ROV-Walsh] in 4 DOF (surge, sway, heave, yaw), with
/// current, wind, waves (JONSWAP, 1st-order wave-frequency motion, 2nd-order slow drift),
/// thruster dynamics and failures, and sensors. The physics and every coefficient are
/// documented in docs/plant-model.md; the coefficients come from the [plant.*] sections of the
/// vessel file.
///
/// Frames and units: SI, angles in radians. Earth frame {e} is NED (x north, y east, z down),
/// heading psi from north, positive clockwise seen from above. Body frame {b}: x forward,
/// y starboard, z down, origin at the centre of gravity (the origin of the vessel file's
/// thruster positions).
///
/// Environment directions are the compass direction the phenomenon comes FROM (0 = from
/// north, pi/2 = from east), the same convention as the scenario files and measurement_t.
/// the paper's direction angles beta_c, beta_w, beta_wave (eq. 5, 12, 13: u_c = V_c cos(beta_c -
/// psi)) are the directions the flow GOES TO: beta = from + pi. Env-I of [DP-tanker] (all at
/// 180 deg) is collinear in either convention.
///
/// Threading: a Plant is a plain value type; no global state; distinct objects may be used
/// from distinct threads. Errors at construction throw hfplant::Error with a clear message;
/// step functions never throw and never produce a non-finite state from finite commands
/// (bad commands are refused and counted, see ThrusterFeedback).
#pragma once

#include "hfplant/error.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace hfplant
{

/// Which model the vessel file selects with [plant] model = "tanker3" | "rov4".
enum class VesselKind { Tanker3, Rov4 };

/// Slow-drift (2nd-order) wave force model, [DP-tanker] eq. 13.
enum class SecondOrder {
    None,  ///< no 2nd-order force (mean drift included only with Full / Newman)
    Full,  ///< full double sum over all frequency pairs with the plant QTF (O(N^2) per sample)
    Newman ///< Newman's approximation T_jk = (T_jj + T_kk)/2 (O(N) per sample)
};

/// Wind-speed spectrum of the gusts (hfplant/wind.hpp, docs/plant-model.md "Wind gusts").
enum class GustSpectrum {
    None,     ///< steady wind (the mean only)
    Npd,      ///< NPD / ISO 19901-1 (Froya), DNV-RP-C205
    Davenport ///< Davenport (L = 1200 m), sigma from the NPD turbulence intensity
};

/// Largest gust component count per direction.
constexpr int HF_PLANT_MAX_GUST_COMPONENTS = 1000;

/// Gusts on top of the mean wind: a longitudinal gust u(t) with the chosen spectrum and,
/// optionally, a transverse gust v(t) with the same spectrum scaled by transverse_ratio^2,
/// which turns the wind's direction by atan2(v, U + u). Seeded from Environment::wave_seed
/// through an independent stream (hfplant::gust_seed).
struct WindGust {
    GustSpectrum spectrum = GustSpectrum::None;
    /// sigma_v / sigma_u, 0..1 (0 = the direction stays the mean one; 0.8 is the IEC 61400-1
    /// ratio of the lateral to the longitudinal turbulence).
    double transverse_ratio = 0.0;
    int components = 200; ///< per direction, 1..HF_PLANT_MAX_GUST_COMPONENTS
};

/// The spectrum named by a scenario file's gust_spectrum ("none", "npd", "davenport");
/// throws Error("...") naming the accepted values otherwise.
GustSpectrum gust_spectrum_from_name(const std::string &name);

/// The environment of a run. All directions "coming from", compass, rad (see file comment).
struct Environment {
    double current_speed_m_s = 0.0; ///< uniform current speed, m/s, >= 0
    double current_from_rad = 0.0;  ///< direction the current comes from, rad
    double wind_speed_m_s = 0.0;    ///< mean wind speed (10 m), m/s, >= 0
    double wind_from_rad = 0.0;     ///< direction the wind comes from, rad
    WindGust wind_gust;             ///< gusts on the mean wind (default none: steady)
    double hs_m = 0.0;              ///< significant wave height, m, >= 0 (0 = no waves)
    double tp_s = 8.0;              ///< JONSWAP peak period, s, > 0
    double gamma = 1.0;             ///< JONSWAP peakedness, 1..10 (1 = Pierson-Moskowitz)
    double wave_from_rad = 0.0;     ///< direction the (long-crested) waves come from, rad
    int wave_components = 50;       ///< N frequency components, 1..HF_PLANT_MAX_WAVE_COMPONENTS
    uint64_t wave_seed = 1;         ///< seed of the random frequencies and phases
    /// Frequency band of the discretised spectrum, rad/s; 0 = automatic
    /// [0.5 omega_p, 3.5 omega_p] (more than 99 % of m0 for any gamma in 1..10).
    double omega_min_rad_s = 0.0;
    double omega_max_rad_s = 0.0;
    bool first_order = false; ///< superpose 1st-order wave-frequency motion (RAO model)
    SecondOrder second_order = SecondOrder::None; ///< slow-drift force model
};

/// Largest wave component count N.
constexpr int HF_PLANT_MAX_WAVE_COMPONENTS = 400;

/// Integration and sensor options of one Plant.
struct Options {
    /// Internal fixed RK4 step, s (0 < dt <= 1). step(dt) splits any dt into internal steps of
    /// at most this size, so the result does not depend on the control period.
    double internal_dt_s = 0.05;
    uint64_t sensor_seed = 2; ///< seed of the sensor noise and dropouts
    bool sensor_noise = true; ///< false = measure() returns exact values (still at antenna)
};

/// One thruster set point. Index i is thruster index i of the vessel file.
struct ThrusterCommand {
    /// Commanded shaft speed, rev/s, signed (thrust = k n |n|). NaN or inf: the command is
    /// refused (thruster goes to zero speed, bad_commands counted). Clamped to the speed that
    /// gives the rated thrust (max_fwd_N / max_rev_N).
    double shaft_rps = 0.0;
    /// Commanded azimuth / rudder angle, rad; ignored for tunnel, fixed and vertical
    /// thrusters. Clamped to [angle_min, angle_max]. NaN: hold the present command.
    double angle_rad = 0.0;
    bool enabled = true; ///< false = commanded to zero speed
};

/// Failure modes that can be injected into one thruster.
enum class FailureMode {
    None,         ///< healthy
    Stop,         ///< drive tripped: shaft spins down, no thrust (FAULT_FAILED)
    StuckCommand, ///< drive ignores new commands and keeps the last one (speed and angle)
    StuckAngle,   ///< azimuth/rudder frozen at an angle, speed still follows commands
    FeedbackLost, ///< physics unchanged, but feedback is frozen at its last value, flagged
    Derate        ///< thrust limited to a factor (0..1) of its rating
};

/// Fault flag bits of ThrusterFeedback::fault_flags (equal to thruster_feedback_t FAULT_*).
enum : int32_t {
    HF_PLANT_FAULT_FAILED = 1,
    HF_PLANT_FAULT_ANGLE_STUCK = 4,
    HF_PLANT_FAULT_SATURATED = 8,
    HF_PLANT_FAULT_BAD_COMMAND = 16,
    HF_PLANT_FAULT_FEEDBACK_LOST = 64
};

/// What one thruster reports (and what it really does: `true_*` fields are never frozen).
struct ThrusterFeedback {
    double shaft_rps = 0.0; ///< reported shaft speed, rev/s (frozen when FeedbackLost)
    double angle_rad = 0.0; ///< reported azimuth / rudder angle, rad (0 for fixed axes)
    double thrust_N = 0.0;  ///< reported thrust along the present axis, N
    double true_shaft_rps = 0.0;
    double true_angle_rad = 0.0;
    double true_thrust_N = 0.0;
    /// Force on the hull in the body frame, N: fx, fy (horizontal) and fz (vertical thrusters).
    double fx_N = 0.0, fy_N = 0.0, fz_N = 0.0;
    FailureMode failure = FailureMode::None;
    int32_t fault_flags = 0;   ///< HF_PLANT_FAULT_* bits
    uint64_t bad_commands = 0; ///< commands refused (NaN / inf) since construction
};

/// Exact vessel state (the "truth"), low-frequency part (no wave-frequency motion).
struct State {
    double time_s = 0.0;
    double x_m = 0.0, y_m = 0.0, z_m = 0.0;       ///< NED position of the body origin, m (z: ROV)
    double psi_rad = 0.0;                         ///< heading, rad, wrapped to [-pi, pi)
    double u_m_s = 0.0, v_m_s = 0.0, w_m_s = 0.0; ///< body velocity over ground, m/s
    double r_rad_s = 0.0;                         ///< yaw rate, rad/s
};

/// Generalised forces on the hull, body frame: [X N, Y N, Z N, N N m] (Z only for the ROV).
using Force4 = std::array<double, 4>;

/// The loads of the last evaluated model state (end of the last step).
struct Loads {
    Force4 current{};        ///< current loads beyond the linear D(0) term: eq. 7-11 (tanker) or
                             ///< the ROV's quadratic damping, relative to the water
    Force4 wind{};           ///< eq. 12 (zero for the ROV)
    Force4 wave2{};          ///< slow-drift 2nd-order wave force incl. mean drift, eq. 13
    Force4 thrust{};         ///< sum of thruster forces (actual thrust along actual angles)
    Force4 linear_damping{}; ///< -D(0) nu_r
    /// -C_RB(nu) nu - C_A(nu_r) nu_r + M_A nu_c' (eq. 4-5): centripetal terms and the Munk
    /// moment of the added mass; conservative in still water.
    Force4 coriolis{};
    double wind_speed_m_s = 0.0; ///< true wind at 10 m incl. gusts (earth frame), m/s
    double wind_from_rad = 0.0;  ///< direction the true wind comes from incl. gusts, rad
};

/// 1st-order wave-frequency motion superposed on the state (zero if first_order is off).
struct WaveMotion {
    double surge_m = 0.0, sway_m = 0.0, yaw_rad = 0.0;       ///< displacement, body axes
    double surge_m_s = 0.0, sway_m_s = 0.0, yaw_rad_s = 0.0; ///< its time derivative
    double elevation_m = 0.0; ///< wave elevation at the earth origin, m
};

/// One sensor sample. Invalid or absent channels are NaN with the valid flag false.
struct Measurement {
    double time_s = 0.0;
    bool pos_valid = false; ///< position fix (GNSS / USBL) present
    bool heading_valid = false;
    bool vel_valid = false; ///< body velocity (speed log / DVL)
    bool yaw_rate_valid = false;
    bool depth_valid = false; ///< ROV only
    bool wind_valid = false;  ///< anemometer (tanker only)
    /// true when the channel produced a new sample at this call (its rate is due); a
    /// channel that is not due repeats its previous sample with fresh = false.
    bool pos_fresh = false, heading_fresh = false;
    /// Position of the body origin, north/east m, derived from the antenna position with the
    /// measured heading (as a DP system does), including WF motion and antenna-lever errors.
    double north_m = 0.0, east_m = 0.0;
    double antenna_north_m = 0.0, antenna_east_m = 0.0; ///< raw antenna position, m
    double heading_rad = 0.0;                           ///< incl. WF yaw, wrapped to [-pi, pi)
    double u_m_s = 0.0, v_m_s = 0.0; ///< body velocity over ground incl. WF velocity
    double yaw_rate_rad_s = 0.0;
    double depth_m = 0.0;
    double wind_speed_m_s = 0.0;     ///< apparent wind speed
    double wind_from_body_rad = 0.0; ///< apparent wind direction it comes from, body, rad
};

/// Which sensor channel a dropout or a freeze applies to.
enum class SensorChannel { Position, Heading, Velocity, YawRate, Depth, Wind };

struct VesselData; // the parsed vessel file: thrusters + [plant.*] (hfplant/vessel_data.hpp)
class PlantImpl;

/// The simulated vessel.
class Plant
{
  public:
    /// Load the vessel file (its [[thruster]] tables and [plant.*] sections) and build the
    /// plant at rest at the earth origin, heading 0, time 0. Throws Error.
    static Plant load(const std::string &vessel_file, const Environment &env,
                      const Options &opt = Options());
    /// Build from already parsed data. Throws Error on out-of-range data.
    Plant(const VesselData &data, const Environment &env, const Options &opt = Options());
    Plant(const Plant &other);
    Plant &operator=(const Plant &other);
    Plant(Plant &&) noexcept;
    Plant &operator=(Plant &&) noexcept;
    ~Plant();

    /// Set position, heading, velocity and time (throws Error on non-finite values).
    /// Thrusters keep their state. Cost O(1).
    void set_state(const State &s);

    /// Number of thrusters (vessel file order).
    std::size_t thruster_count() const;
    /// Set the commands of thrusters 0..n-1 (n <= thruster_count(); extra ignored). The
    /// command holds until replaced. Cost O(n).
    void set_thruster_commands(const ThrusterCommand *cmd, std::size_t n);
    /// Inject a failure into thruster `index` (ignored if out of range). `value`: StuckAngle =
    /// the angle, rad (NaN = present angle); Derate = factor 0..1; unused otherwise.
    void inject_failure(std::size_t index, FailureMode mode, double value = 0.0);
    /// Back to healthy (the command given before the failure applies again).
    void clear_failure(std::size_t index);

    /// Advance the simulation by dt seconds (dt > 0, finite; otherwise nothing happens) with
    /// fixed RK4 steps of at most Options::internal_dt_s. Cost per internal step: the model
    /// (~1 us) + the 2nd-order wave force (Full: ~N^2/2 complex multiply-adds per half step).
    void step(double dt);

    /// The exact low-frequency state.
    State state() const;
    /// Thruster i's feedback (default-constructed value for an out-of-range index).
    ThrusterFeedback thruster_feedback(std::size_t i) const;
    /// Loads at the end of the last step.
    Loads loads() const;
    /// 1st-order wave-frequency motion at the present time (cost O(N)).
    WaveMotion wave_motion() const;
    /// Position of a body-frame point (e.g. the BLS) in NED, m, without WF motion.
    std::array<double, 2> point_ned(double x_body_m, double y_body_m) const;

    /// Take a sensor sample at the present time: noise, dropouts, rates and antenna offset from
    /// [plant.sensors]; includes the WF motion. Advances the sensor random generator.
    Measurement measure();
    /// Force a sensor channel out (true) or back (false); independent of random dropouts.
    void set_sensor_dropout(SensorChannel ch, bool out);
    /// Freeze a sensor channel (true) or release it (false). A frozen channel keeps reporting
    /// the value of its last sample before the freeze, bit for bit, flagged valid and fresh at
    /// its rate, with no noise (a stuck sensor); if it had no valid sample then (dropped out or
    /// not yet measured), its first valid sample after the freeze is the one held. A forced
    /// dropout (set_sensor_dropout) wins over a freeze while it lasts. The noise generator
    /// advances as without the freeze, so the other channels are unchanged and the released
    /// channel resumes exactly the samples it would have given. Position: the antenna and the
    /// derived body-origin position are both held. Cost O(1).
    void set_sensor_freeze(SensorChannel ch, bool frozen);

    /// The data the plant was built from.
    const VesselData &vessel() const;
    /// The environment of the run.
    const Environment &environment() const;

  private:
    std::unique_ptr<PlantImpl> impl_;
};

} // namespace hfplant
