/// @file scenario.hpp
/// Scenario files of hf-plant (config/scenarios/*.toml, format in docs/scenarios.md): vessel,
/// environment, set point or track, failure schedule, scripted open-loop thrust, timing.
/// Read with the plant's own schema-checked TOML reader (hfplant/toml_reader.hpp, toml++). Units
/// inside are SI with angles in radians; files use degrees (`*_deg`) at the edge.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "hfplant/vessel_file.hpp"

namespace hfapp
{

/// Capacity of per-thruster arrays (equals hfplant::kMaxThrusters and the LCM MAX_THRUSTERS).
constexpr int kMaxThrusters = 16;
static_assert(kMaxThrusters == static_cast<int>(hfplant::kMaxThrusters), "capacities differ");
/// Capacity of the track (equals waypoints_t.MAX_WAYPOINTS).
constexpr int kMaxWaypoints = 32;

/// What the controller is asked to do.
enum class Mode { Dp, Track };

/// Environment directions are where the phenomenon comes FROM, compass convention in the NED
/// frame (0 = from north, 90 deg = from east), stored in rad. Env-I of [DP-tanker] has wind,
/// waves and current all from 180 deg (collinear).
struct Current {
    double speed_m_s = 0.0; ///< >= 0
    double from_rad = 0.0;  ///< direction it comes from, rad
};
struct Wind {
    double speed_m_s = 0.0; ///< mean speed at 10 m (1-hour mean), >= 0
    double from_rad = 0.0;
    /// Gust spectrum on the mean wind: "none" (steady), "npd" (ISO 19901-1) or "davenport"
    /// (docs/scenarios.md "Wind gusts"; hfplant::gust_spectrum_from_name maps it).
    std::string gust_spectrum = "none";
    double gust_transverse_ratio = 0.0; ///< sigma_v / sigma_u of the transverse gust, 0..1
    int gust_components = 200;          ///< random-frequency components per direction, 1..1000
};
struct Waves {
    double hs_m = 0.0;  ///< significant height, >= 0 (0 = calm)
    double tp_s = 8.0;  ///< JONSWAP peak period, > 0
    double gamma = 1.0; ///< JONSWAP peakedness, >= 1
    double from_rad = 0.0;
    bool first_order = true; ///< 1st-order wave-frequency motion superposed
    /// Slow-drift 2nd-order force: "full" (double sum), "newman" or "none".
    std::string second_order = "full";
    int components = 50; ///< frequency components, 1..400
};
struct Environment {
    Current current;
    Wind wind;
    Waves waves;
};

/// One track waypoint ([ROV-Walsh] section 5).
struct Waypoint {
    double north_m = 0.0;
    double east_m = 0.0;
    double heading_rad = 0.0;
};

/// Fault actions; values equal holdfast::fault_injection_t ACTION_* constants.
enum class FaultAction : int8_t {
    Fail = 1,          ///< thruster(s) stop: no thrust
    Recover = 2,       ///< thruster(s) or sensor back in service
    StickAngle = 3,    ///< azimuth/rudder angle frozen at `value` rad (NaN = present angle)
    Derate = 4,        ///< thrust limited to `value` (0..1) of the rating
    SensorDropout = 5, ///< sensor channel `sensor` lost
    StuckCommand = 6,  ///< drive keeps its last command
    FeedbackLost = 7,  ///< drive feedback frozen
    SensorFreeze = 8   ///< sensor channel `sensor` repeats its last value, valid, no noise
};

/// Sensor channels; values equal holdfast::fault_injection_t SENSOR_* constants.
enum class Sensor : int8_t {
    None = 0,
    Pos = 1,
    Heading = 2,
    Vel = 3,
    YawRate = 4,
    Depth = 5,
    Wind = 6
};

/// One fault to apply at sim time at_s: from the scenario's failure schedule or from LCM.
/// Thruster actions name thrusters by index mask (the file names them by vessel-file id or by
/// power group; the loader resolves both to the mask).
struct Fault {
    double at_s = 0.0; ///< >= 0
    FaultAction action = FaultAction::Fail;
    uint32_t thruster_mask = 0; ///< bit i = thruster index i (thruster actions)
    int32_t power_group = -1;   ///< the group named in the file/message, -1 = none
    Sensor sensor = Sensor::None;
    double value = 0.0; ///< StickAngle: rad (NaN = present); Derate: factor 0..1
    uint32_t line = 0;  ///< line in the scenario file (0 = from LCM)
};

/// Scripted thrust for --open-loop: from at_s on, thruster index i gets thrust_N[i] and
/// angle_rad[i] (until the next step). Before the first step all thrust is zero.
struct ThrustStep {
    double at_s = 0.0;
    std::vector<double> thrust_N;  ///< one per thruster index (vessel order)
    std::vector<double> angle_rad; ///< one per thruster index, or empty (all 0)
    uint32_t line = 0;
};

/// A loaded scenario.
struct Scenario {
    std::string path; ///< the file it came from
    std::string name;
    std::string description;
    std::string vessel_path;      ///< resolved vessel file path (exists)
    hfplant::VesselFile vessel;   ///< the vessel file, loaded and checked (load_vessel_file)
    double duration_s = 0.0;      ///< > 0
    double dt_s = 0.05;           ///< plant integration step, > 0
    double meas_period_s = 0.5;   ///< measurement (control) period, a multiple of dt_s
    double reply_timeout_s = 2.0; ///< lockstep: wall-clock wait for a command, > 0
    uint64_t seed = 1;            ///< random seed (waves; sensor noise uses seed + 1)
    bool sensor_noise = true;     ///< false = exact measurements
    Mode mode = Mode::Dp;

    std::array<double, 3> initial_pose{}; ///< north m, east m, heading rad
    std::array<double, 3> initial_vel{};  ///< u m/s, v m/s, r rad/s
    double initial_depth_m = 0.0;

    std::array<double, 2> setpoint_ned_m{}; ///< DP: control-point target, m
    double setpoint_heading_rad = 0.0;
    double setpoint_depth_m = 0.0;

    std::vector<Waypoint> waypoints; ///< TRACK: at least 2
    double accept_radius_m = 2.0;
    double track_speed_m_s = 0.0; ///< 0 = vessel's max surge speed
    double track_depth_m = 0.0;

    Environment env;
    std::vector<Fault> failures;           ///< sorted by at_s
    std::vector<ThrustStep> thrust_script; ///< sorted by at_s
};

/// Name of a fault action as written in scenario files ("fail", ...); "?" if unknown.
const char *fault_action_name(FaultAction a);

/// Load and validate a scenario file and the vessel file it names. The vessel path is tried
/// relative to the scenario's directory, then to repo_root (the source tree; may be empty).
/// On error returns false and err is "file:line: table.key: what is wrong" (line omitted where
/// none applies); vessel-file errors come from hfplant::load_vessel_file and name the vessel
/// file. Every key is checked: unknown tables and keys are refused, numbers must be finite and
/// in range, thruster ids and power groups must exist in the vessel, [[thrust]] arrays must
/// have one element per thruster. Cost: two file parses.
bool load_scenario(const std::string &path, const std::string &repo_root, Scenario &out,
                   std::string &err);

} // namespace hfapp
