// Vessel file -> VesselFile: the plant's own reading of [vessel] and [[thruster]], with the
// checks of docs/vessel-file.md (the controller-only tables are checked, not kept).
#include "hfplant/vessel_file.hpp"

#include "hfplant/angles.hpp"
#include "hfplant/toml_reader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace hfplant
{

namespace
{

constexpr int64_t kInt32Max = std::numeric_limits<int32_t>::max();
const char *const kDoc = "docs/vessel-file.md";

const std::vector<TableSchema> &controller_schema()
{
    static const std::vector<TableSchema> s = {
        {"", false, {}},
        {"vessel",
         false,
         {"name", "length_m", "beam_m", "draft_m", "displacement_m3", "block_coeff", "allocation",
          "control_point_m", "mass_diag", "damp_lin"}},
        {"control", false, {"kp", "kd", "ki", "ti_s", "bias_feedforward"}},
        {"guidance",
         false,
         {"max_speed_m_s", "max_yaw_rate_deg_s", "max_accel_m_s2", "max_yaw_accel_deg_s2"}},
        {"estimator", false, {"wave_peak_period_s", "wave_damping", "meas_std", "wave_std"}},
        {"depth",
         false,
         {"enabled", "kp_N_m", "kd_N_s_m", "ki_N_m_s", "mass_kg", "damp_N_s_m", "max_speed_m_s"}},
        {"thruster",
         true,
         {"id", "name", "type", "position_m", "direction_deg", "max_thrust_fwd_N",
          "max_thrust_rev_N", "thrust_coeff_N_s2", "angle_min_deg", "angle_max_deg",
          "angle_rate_deg_s", "speed_rate_rpm_s", "time_const_s", "power_group"}},
    };
    return s;
}

std::string fmt_g(double v)
{
    char b[40];
    (void)std::snprintf(b, sizeof b, "%g", v);
    return b;
}

void read_vessel_table(const TomlFile &f, VesselFile &v)
{
    const TableReader t = f.need_table("vessel");
    v.name = t.str("name", 31);
    v.length_m = t.num("length_m", Range::positive());
    v.beam_m = t.num_or("beam_m", Range::positive(), 0.0);
    v.draft_m = t.num_or("draft_m", Range::positive(), 0.0);
    v.displacement_m3 = t.num_or("displacement_m3", Range::positive(), 0.0);
    v.block_coeff = t.num_or("block_coeff", Range::frac(), 0.0);
    v.allocation = t.str("allocation", 15);
    if (v.allocation != "walsh" && v.allocation != "minpower" && v.allocation != "auto") {
        t.fail("allocation", "unknown method \"" + v.allocation + "\" (walsh, minpower or auto)");
    }
    const std::vector<double> cp = t.vec("control_point_m", 2, 2, Range::any());
    v.control_point_m = {cp[0], cp[1]};
    const std::vector<double> m = t.vec("mass_diag", 3, 3, Range::positive());
    const std::vector<double> d = t.vec("damp_lin", 3, 3, Range::nonneg());
    for (std::size_t k = 0; k < 3; ++k) {
        v.mass_diag[k] = m[k];
        v.damp_lin[k] = d[k];
    }
}

// The controller's tables: checked like the controller's loader does, values not kept.
void check_controller_tables(const TomlFile &f)
{
    const TableReader c = f.need_table("control");
    (void)c.vec("kp", 3, 3, Range::positive());
    (void)c.vec("kd", 3, 3, Range::nonneg());
    (void)c.vec("ki", 3, 3, Range::nonneg());
    (void)c.num("ti_s", Range::positive());
    (void)c.flag_or("bias_feedforward", false);

    const TableReader g = f.need_table("guidance");
    (void)g.vec("max_speed_m_s", 2, 2, Range::positive());
    (void)g.num("max_yaw_rate_deg_s", Range::positive());
    (void)g.vec("max_accel_m_s2", 2, 2, Range::positive());
    (void)g.num("max_yaw_accel_deg_s2", Range::positive());

    const TableReader e = f.need_table("estimator");
    (void)e.num("wave_peak_period_s", Range::positive());
    (void)e.num("wave_damping", Range::closed(0.0, 1.0));
    (void)e.vec_or_empty("meas_std", 3, 3, Range::positive());
    (void)e.vec_or_empty("wave_std", 3, 3, Range::positive());
}

bool parse_type(const std::string &s, ThrusterType &out)
{
    for (ThrusterType t : {ThrusterType::Tunnel, ThrusterType::Fixed, ThrusterType::Azimuth,
                           ThrusterType::MainRudder, ThrusterType::Vertical}) {
        if (s == thruster_type_name(t)) {
            out = t;
            return true;
        }
    }
    return false;
}

ThrusterConfig read_thruster(const TableReader &t)
{
    ThrusterConfig th;
    th.id = static_cast<int32_t>(t.integer("id", 0, kInt32Max));
    th.name = t.str("name", 23);
    const std::string type = t.str("type", 15);
    if (!parse_type(type, th.type)) {
        t.fail("type", "unknown thruster type \"" + type +
                           "\" (tunnel, fixed, azimuth, main_rudder or vertical)");
    }
    const std::vector<double> pos = t.vec("position_m", 3, 3, Range::any());
    th.x_m = pos[0];
    th.y_m = pos[1];
    th.z_m = pos[2];
    const bool axial = th.type == ThrusterType::Tunnel || th.type == ThrusterType::Fixed;
    if (th.type == ThrusterType::Vertical) {
        if (t.has("direction_deg")) {
            t.fail("direction_deg", "does not apply to a vertical thruster (+thrust is along +z)");
        }
    } else {
        th.direction_rad = (axial ? t.num("direction_deg", Range::any())
                                  : t.num_or("direction_deg", Range::any(), 0.0)) *
                           kDegToRad;
    }
    th.max_fwd_N = t.num("max_thrust_fwd_N", Range::positive());
    th.max_rev_N = t.num("max_thrust_rev_N", Range::nonneg());
    th.k_thrust_N_s2 = t.num("thrust_coeff_N_s2", Range::positive());
    // rpm/s -> rev/s^2
    th.speed_rate_rps_s = t.num("speed_rate_rpm_s", Range::positive()) / 60.0;
    th.time_const_s = t.num("time_const_s", Range::nonneg());
    th.power_group = static_cast<int32_t>(t.integer("power_group", 0, kInt32Max));
    if (th.rotates()) {
        const double amin = t.num("angle_min_deg", Range::any());
        const double amax = t.num("angle_max_deg", Range::any());
        const double rate = t.num("angle_rate_deg_s", Range::positive());
        if (amin > amax) {
            t.fail("angle_max_deg",
                   "angle_min_deg (" + fmt_g(amin) + ") > angle_max_deg (" + fmt_g(amax) + ")");
        }
        if (amin < -360.0 || amax > 360.0 || amax - amin > 360.0) {
            t.fail("angle_max_deg", "sector [" + fmt_g(amin) + ", " + fmt_g(amax) +
                                        "] deg must lie in [-360, 360] and span <= 360 deg");
        }
        if (th.type == ThrusterType::MainRudder &&
            !(amin > -90.0 && amax < 90.0 && amin <= 0.0 && amax >= 0.0)) {
            t.fail("angle_max_deg", "rudder limits [" + fmt_g(amin) + ", " + fmt_g(amax) +
                                        "] deg must contain 0 and lie within (-90, 90)");
        }
        th.angle_min_rad = amin * kDegToRad;
        th.angle_max_rad = amax * kDegToRad;
        th.angle_rate_rad_s = rate * kDegToRad;
    } else {
        for (const char *k : {"angle_min_deg", "angle_max_deg", "angle_rate_deg_s"}) {
            if (t.has(k)) {
                t.fail(k, std::string("does not apply to a thruster of type \"") +
                              thruster_type_name(th.type) + "\"");
            }
        }
    }
    return th;
}

void read_thrusters(const TomlFile &f, VesselFile &v)
{
    const std::vector<TableReader> ts = f.array("thruster");
    if (ts.empty()) {
        throw Error(f.path() + ": thruster: no [[thruster]] entries");
    }
    if (ts.size() > kMaxThrusters) {
        ts[kMaxThrusters].fail(nullptr, "too many thrusters: " + std::to_string(ts.size()) +
                                            ", at most " + std::to_string(kMaxThrusters));
    }
    for (std::size_t i = 0; i < ts.size(); ++i) {
        v.thrusters.push_back(read_thruster(ts[i]));
        for (std::size_t j = 0; j < i; ++j) {
            if (v.thrusters[j].id == v.thrusters[i].id) {
                ts[i].fail("id", "duplicate id " + std::to_string(v.thrusters[i].id) +
                                     " (also thruster[" + std::to_string(j) + "], line " +
                                     std::to_string(ts[j].key_line("id")) + ")");
            }
        }
    }
}

void read_depth(const TomlFile &f, VesselFile &v)
{
    const TableReader t = f.table("depth");
    if (!t.present()) {
        return; // optional: no heave loop
    }
    const bool en = t.flag("enabled");
    // With enabled = false the gains may be left out; present values are still checked.
    const auto check = [&](const char *key, const Range &r) {
        if (en) {
            (void)t.num(key, r);
        } else {
            (void)t.num_or(key, r, 0.0);
        }
    };
    check("kp_N_m", Range::positive());
    check("kd_N_s_m", Range::nonneg());
    check("ki_N_m_s", Range::nonneg());
    check("mass_kg", Range::positive());
    check("damp_N_s_m", Range::nonneg());
    check("max_speed_m_s", Range::positive());
    if (en && std::none_of(v.thrusters.begin(), v.thrusters.end(), [](const ThrusterConfig &th) {
            return th.type == ThrusterType::Vertical;
        })) {
        t.fail("enabled", "true needs at least one thruster of type \"vertical\"");
    }
    v.depth_enabled = en;
}

} // namespace

const char *thruster_type_name(ThrusterType t)
{
    switch (t) {
    case ThrusterType::Tunnel:
        return "tunnel";
    case ThrusterType::Fixed:
        return "fixed";
    case ThrusterType::Azimuth:
        return "azimuth";
    case ThrusterType::MainRudder:
        return "main_rudder";
    case ThrusterType::Vertical:
        return "vertical";
    }
    return "?";
}

int horizontal_rank(const std::vector<ThrusterConfig> &thr)
{
    std::vector<std::array<double, 3>> cols;
    for (const ThrusterConfig &t : thr) {
        if (t.type == ThrusterType::Tunnel || t.type == ThrusterType::Fixed) {
            const double c = std::cos(t.direction_rad), s = std::sin(t.direction_rad);
            cols.push_back({c, s, t.x_m * s - t.y_m * c});
        } else if (t.rotates()) {
            cols.push_back({1.0, 0.0, -t.y_m});
            cols.push_back({0.0, 1.0, t.x_m});
        }
    }
    // Gaussian elimination with partial pivoting on the 3 rows; the moment row is scaled by the
    // largest lever arm so that the tolerance means the same in every row.
    double lever = 1.0;
    for (const auto &c : cols) {
        lever = std::max(lever, std::fabs(c[2]));
    }
    std::array<std::vector<double>, 3> a;
    for (const auto &c : cols) {
        a[0].push_back(c[0]);
        a[1].push_back(c[1]);
        a[2].push_back(c[2] / lever);
    }
    const std::size_t m = cols.size();
    int rank = 0;
    std::array<bool, 3> done{};
    for (std::size_t j = 0; j < m && rank < 3; ++j) {
        int piv = -1;
        double best = 1e-9;
        for (int r = 0; r < 3; ++r) {
            const auto ru = static_cast<std::size_t>(r);
            if (!done[ru] && std::fabs(a[ru][j]) > best) {
                best = std::fabs(a[ru][j]);
                piv = r;
            }
        }
        if (piv < 0) {
            continue;
        }
        const auto pu = static_cast<std::size_t>(piv);
        done[pu] = true;
        ++rank;
        for (std::size_t r = 0; r < 3; ++r) {
            if (!done[r]) {
                const double q = a[r][j] / a[pu][j];
                for (std::size_t k = j; k < m; ++k) {
                    a[r][k] -= q * a[pu][k];
                }
            }
        }
    }
    return rank;
}

VesselFile read_vessel_file(const TomlFile &f)
{
    // the [plant] tables belong to load_vessel_data (vessel_data.hpp)
    f.check_schema(controller_schema(), "plant");
    VesselFile v;
    v.source = f.path();
    read_vessel_table(f, v);
    check_controller_tables(f);
    read_thrusters(f, v);
    read_depth(f, v);
    const int rank = horizontal_rank(v.thrusters);
    if (rank < 3) {
        std::size_t m = 0;
        for (const ThrusterConfig &t : v.thrusters) {
            m += t.rotates() ? 2U : (t.type == ThrusterType::Vertical ? 0U : 1U);
        }
        throw Error(f.path() +
                    ": thruster: the horizontal thrusters cannot control surge, sway and yaw "
                    "(rank of T over all " +
                    std::to_string(m) + " columns is " + std::to_string(rank) + " < 3)");
    }
    return v;
}

const std::vector<TableSchema> &vessel_file_schema()
{
    return controller_schema();
}

VesselFile load_vessel_file(const std::string &path)
{
    const TomlFile f(path, kDoc);
    return read_vessel_file(f);
}

} // namespace hfplant
