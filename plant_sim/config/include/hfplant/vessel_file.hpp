/// @file vessel_file.hpp
/// The plant simulator's reading of a vessel file (config/vessels/*.toml, format in
/// docs/vessel-file.md): the vessel particulars and the thrusters, in the plant's own types.
/// The plant does not use the firmware's loader: a unit or sign slip in one reader then shows
/// up as a disagreement (tests/agreement) instead of hitting plant and controller alike.
/// Every number is SI with angles in radians; the file has degrees and rpm/s at the edge.
#pragma once

#include "hfplant/error.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hfplant
{

class TomlFile;

/// Capacity of the thruster list (equals the LCM types' MAX_THRUSTERS; the app checks it).
constexpr std::size_t kMaxThrusters = 16;

/// Thruster types of the vessel file's `type` key.
enum class ThrusterType {
    Tunnel,     ///< fixed axis (usually sideways), reversible
    Fixed,      ///< fixed axis at any horizontal angle (the ROV's X layout)
    Azimuth,    ///< rotatable about z within [angle_min, angle_max]
    MainRudder, ///< main propeller with rudder: a virtual azimuth limited to the rudder angles
    Vertical    ///< heave thruster, +thrust along +z (down)
};

/// The file's name of a type ("tunnel", ...).
const char *thruster_type_name(ThrusterType t);

/// One [[thruster]] of the vessel file, SI.
struct ThrusterConfig {
    int32_t id = 0;   ///< the file's id, unique, >= 0
    std::string name; ///< 1..23 characters
    ThrusterType type = ThrusterType::Tunnel;
    double x_m = 0.0, y_m = 0.0, z_m = 0.0; ///< position in the body frame (origin at the CG)
    double direction_rad = 0.0;             ///< angle of +thrust (zero command) from +x toward +y
    double max_fwd_N = 0.0;                 ///< rated forward thrust, > 0
    double max_rev_N = 0.0;                 ///< rated reverse thrust, >= 0
    double k_thrust_N_s2 = 0.0;             ///< thrust = k n|n|, n in rev/s, > 0
    double angle_min_rad = 0.0;             ///< azimuth / rudder sector (0 for the others)
    double angle_max_rad = 0.0;
    double angle_rate_rad_s = 0.0; ///< azimuth / rudder slew rate, > 0 (0 for the others)
    double speed_rate_rps_s = 0.0; ///< shaft acceleration limit, rev/s^2, > 0
    double time_const_s = 0.0;     ///< first-order thrust lag, >= 0
    int32_t power_group = 0;       ///< thrusters of one group fail together, >= 0

    /// Azimuth or main propeller with rudder (has an angle).
    bool rotates() const
    {
        return type == ThrusterType::Azimuth || type == ThrusterType::MainRudder;
    }
};

/// The vessel file as the plant reads it: [vessel], the [[thruster]] list and the depth flag.
/// The controller-only tables ([control], [guidance], [estimator], [depth] gains) are checked
/// (keys, types, finite, ranges) but not kept.
struct VesselFile {
    std::string source; ///< the file name, for messages
    std::string name;   ///< [vessel] name
    double length_m = 0.0;
    double beam_m = 0.0;                     ///< 0 = not in the file
    double draft_m = 0.0;                    ///< 0 = not in the file
    double displacement_m3 = 0.0;            ///< 0 = not in the file
    double block_coeff = 0.0;                ///< 0 = not in the file
    std::string allocation;                  ///< "walsh", "minpower" or "auto"
    std::array<double, 2> control_point_m{}; ///< body x, y of the controlled point
    std::array<double, 3> mass_diag{};       ///< the controller's diag(M_RB + A(0))
    std::array<double, 3> damp_lin{};        ///< the controller's diag(D(0))
    bool depth_enabled = false;              ///< [depth] enabled (heave loop)
    std::vector<ThrusterConfig> thrusters;   ///< 1..kMaxThrusters, in file order
};

/// Read and check a vessel file: every table and key of docs/vessel-file.md with the same rules
/// as the controller's loader (and the [plant.*] key names; their values are read by
/// load_vessel_data). Throws Error("file:line: table.key: what is wrong").
VesselFile load_vessel_file(const std::string &path);

/// The same on an already parsed file.
VesselFile read_vessel_file(const TomlFile &file);

struct TableSchema;
/// The schema of the vessel file's controller-side tables ([vessel], [control], [guidance],
/// [estimator], [depth], [[thruster]]; the [plant] tables are the plant model's).
const std::vector<TableSchema> &vessel_file_schema();

/// Rank of the horizontal configuration matrix T (3 x columns) over all thrusters: tunnel and
/// fixed give one column [cos a, sin a, x sin a - y cos a], azimuth and main_rudder two,
/// [1, 0, -y] and [0, 1, x]; vertical none. Used to refuse layouts that cannot act in surge,
/// sway and yaw.
int horizontal_rank(const std::vector<ThrusterConfig> &thr);

} // namespace hfplant
