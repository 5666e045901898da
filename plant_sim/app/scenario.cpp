// Scenario loader: a schema walk over the file parsed by the plant's TOML reader (toml++). Every
// accepted table and key is listed here once (kSchema); anything else is an error naming file,
// line and key.
#include "scenario.hpp"

#include "hfplant/toml_reader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sys/stat.h>

namespace hfapp
{
namespace
{

using hfplant::Range;
using hfplant::TableReader;
using hfplant::TableSchema;
using hfplant::TomlFile;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// Built on first use (a static vector's constructor could throw before main).
const std::vector<TableSchema> &schema()
{
    static const std::vector<TableSchema> s = {
        {"", false, {}},
        {"scenario",
         false,
         {"name", "description", "vessel", "mode", "duration_s", "dt_s", "meas_period_s",
          "reply_timeout_s", "seed", "sensor_noise"}},
        {"initial",
         false,
         {"pos_ned_m", "heading_deg", "vel_body_m_s", "yaw_rate_deg_s", "depth_m"}},
        {"setpoint", false, {"pos_ned_m", "heading_deg", "depth_m"}},
        {"track", false, {"accept_radius_m", "speed_m_s", "depth_m"}},
        {"environment", false, {}},
        {"environment.current", false, {"speed_m_s", "from_deg"}},
        {"environment.wind",
         false,
         {"speed_m_s", "from_deg", "gust_spectrum", "gust_transverse_ratio", "gust_components"}},
        {"environment.waves",
         false,
         {"hs_m", "tp_s", "gamma", "from_deg", "first_order", "second_order", "components"}},
        {"waypoint", true, {"north_m", "east_m", "heading_deg"}},
        {"failure",
         true,
         {"at_s", "action", "thrusters", "power_group", "sensor", "angle_deg", "factor"}},
        {"thrust", true, {"at_s", "thrust_N", "angle_deg"}},
    };
    return s;
}

bool file_exists(const std::string &p)
{
    struct stat st;
    return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::string dir_of(const std::string &p)
{
    const auto slash = p.find_last_of('/');
    return slash == std::string::npos ? std::string(".") : p.substr(0, slash);
}

constexpr std::pair<const char *, FaultAction> kActionNames[] = {
    {"fail", FaultAction::Fail},
    {"recover", FaultAction::Recover},
    {"stick_angle", FaultAction::StickAngle},
    {"derate", FaultAction::Derate},
    {"sensor_dropout", FaultAction::SensorDropout},
    {"stuck_command", FaultAction::StuckCommand},
    {"feedback_lost", FaultAction::FeedbackLost},
    {"sensor_freeze", FaultAction::SensorFreeze},
};

bool parse_action(const std::string &s, FaultAction &a)
{
    for (const auto &n : kActionNames) {
        if (s == n.first) {
            a = n.second;
            return true;
        }
    }
    return false;
}

bool parse_sensor(const std::string &s, Sensor &out)
{
    static const std::pair<const char *, Sensor> names[] = {
        {"position", Sensor::Pos},     {"heading", Sensor::Heading}, {"velocity", Sensor::Vel},
        {"yaw_rate", Sensor::YawRate}, {"depth", Sensor::Depth},     {"wind", Sensor::Wind},
    };
    for (const auto &n : names) {
        if (s == n.first) {
            out = n.second;
            return true;
        }
    }
    return false;
}

// An angle in degrees within [-360, 360] -> rad; def_rad when absent and not required.
double angle_deg(const TableReader &t, const char *key, bool required, double def_rad)
{
    const Range r = Range::closed(-360.0, 360.0);
    return (required ? t.num(key, r) : t.num_or(key, r, def_rad / kDeg)) * kDeg;
}

void read_failure(const TableReader &t, const Scenario &sc, Fault &f)
{
    const std::size_t n_thr = sc.vessel.thrusters.size();
    f.line = t.line();
    f.at_s = t.num("at_s", Range::closed(0.0, 1e7));
    const std::string action = t.str("action");
    if (!parse_action(action, f.action)) {
        t.fail("action", "must be one of fail, recover, stick_angle, derate, stuck_command, "
                         "feedback_lost, sensor_dropout, sensor_freeze; got \"" +
                             action + "\"");
    }
    if (f.action == FaultAction::StickAngle) {
        f.value = angle_deg(t, "angle_deg", false, std::nan(""));
    } else if (f.action == FaultAction::Derate) {
        f.value = t.num("factor", Range::closed(0.0, 1.0));
    }
    if (t.has("sensor")) {
        const std::string sensor = t.str("sensor");
        if (!parse_sensor(sensor, f.sensor)) {
            t.fail("sensor",
                   "must be one of position, heading, velocity, yaw_rate, depth, wind; got \"" +
                       sensor + "\"");
        }
    }
    const bool by_ids = t.has("thrusters");
    const bool by_group = t.has("power_group");
    const bool sensor_action = f.action == FaultAction::SensorDropout ||
                               f.action == FaultAction::SensorFreeze ||
                               (f.action == FaultAction::Recover && f.sensor != Sensor::None);
    if (sensor_action) {
        if (f.sensor == Sensor::None || by_ids || by_group) {
            t.fail(nullptr, "a sensor action needs 'sensor' and no 'thrusters' or 'power_group'");
        }
    } else if (f.sensor != Sensor::None) {
        t.fail("sensor", "only for action sensor_dropout, sensor_freeze or recover");
    } else if (by_ids == by_group) {
        t.fail(nullptr, "give exactly one of 'thrusters' (ids) or 'power_group'");
    } else if (by_ids) {
        for (double id : t.vec("thrusters", 1, kMaxThrusters, Range::closed(-1e6, 1e6))) {
            std::size_t i = 0;
            while (i < n_thr && static_cast<double>(sc.vessel.thrusters[i].id) != id) {
                ++i;
            }
            if (i == n_thr) {
                char buf[96];
                (void)std::snprintf(buf, sizeof buf, "no thruster with id %g in the vessel file",
                                    id);
                t.fail("thrusters", buf);
            }
            f.thruster_mask |= 1u << i;
        }
    } else {
        const double g = t.num("power_group", Range::closed(-1e6, 1e6));
        f.power_group = static_cast<int32_t>(g);
        for (std::size_t i = 0; i < n_thr; ++i) {
            if (static_cast<double>(sc.vessel.thrusters[i].power_group) == g) {
                f.thruster_mask |= 1u << i;
            }
        }
        if (f.thruster_mask == 0) {
            t.fail("power_group",
                   "no thruster of the vessel is in power group " + std::to_string(f.power_group));
        }
    }
}

void load(const std::string &path, const std::string &repo_root, Scenario &out)
{
    const TomlFile doc(path, "docs/scenarios.md");
    doc.check_schema(schema());

    const TableReader ts = doc.need_table("scenario");
    out.name = ts.str("name");
    out.description = ts.str_or("description", "");
    const std::string vessel = ts.str("vessel");
    const std::string mode = ts.str("mode");
    out.duration_s = ts.num("duration_s", Range::closed(1e-3, 1e7));
    out.dt_s = ts.num_or("dt_s", Range::closed(1e-4, 1.0), out.dt_s);
    out.meas_period_s = ts.num_or("meas_period_s", Range::closed(1e-4, 60.0), out.meas_period_s);
    out.reply_timeout_s =
        ts.num_or("reply_timeout_s", Range::closed(1e-3, 3600.0), out.reply_timeout_s);
    const double seed = ts.num_or("seed", Range::closed(0.0, 4294967295.0), 1.0);
    if (seed != std::floor(seed)) {
        ts.fail("seed", "must be an integer");
    }
    out.seed = static_cast<uint64_t>(seed);
    out.sensor_noise = ts.flag_or("sensor_noise", true);
    if (mode == "dp") {
        out.mode = Mode::Dp;
    } else if (mode == "track") {
        out.mode = Mode::Track;
    } else {
        ts.fail("mode", "must be \"dp\" or \"track\", got \"" + mode + "\"");
    }
    // The measurement period must hold a whole number of plant steps.
    const double ratio = out.meas_period_s / out.dt_s;
    if (std::fabs(ratio - std::round(ratio)) > 1e-6 * ratio || std::round(ratio) < 1.0) {
        ts.fail("meas_period_s", "must be a positive whole multiple of dt_s");
    }
    const std::string cand1 =
        vessel.empty() || vessel[0] == '/' ? vessel : dir_of(path) + "/" + vessel;
    const std::string cand2 = repo_root.empty() ? cand1 : repo_root + "/" + vessel;
    if (file_exists(cand1)) {
        out.vessel_path = cand1;
    } else if (!vessel.empty() && vessel[0] != '/' && file_exists(cand2)) {
        out.vessel_path = cand2;
    } else {
        ts.fail("vessel",
                "file '" + vessel + "' not found (relative to the scenario's folder or the repo)");
    }
    try {
        out.vessel = hfplant::load_vessel_file(out.vessel_path);
    } catch (const hfplant::Error &e) {
        throw hfplant::Error(path + ": vessel '" + vessel + "': " + e.what());
    }
    const std::size_t n_thr = out.vessel.thrusters.size();

    const TableReader ti = doc.table("initial");
    const auto p0 = ti.vec_or_empty("pos_ned_m", 2, 2, Range::closed(-1e7, 1e7));
    if (p0.size() == 2) {
        out.initial_pose[0] = p0[0];
        out.initial_pose[1] = p0[1];
    }
    out.initial_pose[2] = angle_deg(ti, "heading_deg", false, 0.0);
    const auto v0 = ti.vec_or_empty("vel_body_m_s", 2, 2, Range::closed(-50.0, 50.0));
    if (v0.size() == 2) {
        out.initial_vel[0] = v0[0];
        out.initial_vel[1] = v0[1];
    }
    out.initial_vel[2] = ti.num_or("yaw_rate_deg_s", Range::closed(-360.0, 360.0), 0.0) * kDeg;
    out.initial_depth_m = ti.num_or("depth_m", Range::closed(0.0, 11000.0), 0.0);

    if (out.mode == Mode::Dp) {
        const TableReader tsp = doc.table("setpoint");
        if (!tsp.present()) {
            throw hfplant::Error(path + ": mode \"dp\" needs a [setpoint] table");
        }
        const auto p = tsp.vec("pos_ned_m", 2, 2, Range::closed(-1e7, 1e7));
        out.setpoint_ned_m = {p[0], p[1]};
        out.setpoint_heading_rad = angle_deg(tsp, "heading_deg", true, 0.0);
        out.setpoint_depth_m = tsp.num_or("depth_m", Range::closed(0.0, 11000.0), 0.0);
    }

    const std::vector<TableReader> wps = doc.array("waypoint");
    if (out.mode == Mode::Track) {
        const TableReader tt = doc.table("track");
        out.accept_radius_m =
            tt.num_or("accept_radius_m", Range::closed(0.01, 1e4), out.accept_radius_m);
        out.track_speed_m_s = tt.num_or("speed_m_s", Range::closed(0.0, 50.0), 0.0);
        out.track_depth_m = tt.num_or("depth_m", Range::closed(0.0, 11000.0), 0.0);
        if (wps.size() < 2 || wps.size() > static_cast<std::size_t>(kMaxWaypoints)) {
            throw hfplant::Error(path + ": mode \"track\" needs 2.." +
                                 std::to_string(kMaxWaypoints) + " [[waypoint]] tables, found " +
                                 std::to_string(wps.size()));
        }
    } else if (!wps.empty()) {
        wps[0].fail(nullptr, "waypoints need mode \"track\"");
    }
    for (const TableReader &t : wps) {
        Waypoint w;
        w.north_m = t.num("north_m", Range::closed(-1e7, 1e7));
        w.east_m = t.num("east_m", Range::closed(-1e7, 1e7));
        w.heading_rad = angle_deg(t, "heading_deg", true, 0.0);
        out.waypoints.push_back(w);
    }

    const TableReader tc = doc.table("environment.current");
    if (tc.present()) {
        out.env.current.speed_m_s = tc.num("speed_m_s", Range::closed(0.0, 10.0));
        out.env.current.from_rad = angle_deg(tc, "from_deg", true, 0.0);
    }
    const TableReader tw = doc.table("environment.wind");
    if (tw.present()) {
        out.env.wind.speed_m_s = tw.num("speed_m_s", Range::closed(0.0, 100.0));
        out.env.wind.from_rad = angle_deg(tw, "from_deg", true, 0.0);
        // gusts (docs/scenarios.md "Wind gusts"): spectrum, transverse ratio, components
        out.env.wind.gust_spectrum = tw.str_or("gust_spectrum", "none");
        const std::string gs = out.env.wind.gust_spectrum;
        if (gs != "none" && gs != "npd" && gs != "davenport") {
            tw.fail("gust_spectrum",
                    "must be \"none\", \"npd\" or \"davenport\", got \"" + gs + "\"");
        }
        out.env.wind.gust_transverse_ratio =
            tw.num_or("gust_transverse_ratio", Range::closed(0.0, 1.0), 0.0);
        const double gc = tw.num_or("gust_components", Range::closed(1.0, 1000.0), 200.0);
        if (gc != std::floor(gc)) {
            tw.fail("gust_components", "must be an integer");
        }
        out.env.wind.gust_components = static_cast<int>(gc);
    }
    const TableReader twv = doc.table("environment.waves");
    if (twv.present()) {
        out.env.waves.hs_m = twv.num("hs_m", Range::closed(0.0, 30.0));
        out.env.waves.tp_s = twv.num("tp_s", Range::closed(1.0, 40.0));
        out.env.waves.gamma = twv.num_or("gamma", Range::closed(1.0, 10.0), 1.0);
        out.env.waves.from_rad = angle_deg(twv, "from_deg", true, 0.0);
        out.env.waves.first_order = twv.flag_or("first_order", true);
        out.env.waves.second_order = twv.str_or("second_order", "full");
        out.env.waves.components =
            static_cast<int>(twv.num_or("components", Range::closed(1.0, 400.0), 50.0));
        const std::string so = out.env.waves.second_order;
        if (so != "full" && so != "newman" && so != "none") {
            twv.fail("second_order",
                     "must be \"full\", \"newman\" or \"none\", got \"" + so + "\"");
        }
    }

    for (const TableReader &t : doc.array("failure")) {
        Fault f;
        read_failure(t, out, f);
        out.failures.push_back(f);
    }

    for (const TableReader &t : doc.array("thrust")) {
        ThrustStep st;
        st.line = t.line();
        st.at_s = t.num("at_s", Range::closed(0.0, 1e7));
        // one value per thruster, in vessel-file order
        st.thrust_N = t.vec("thrust_N", n_thr, n_thr, Range::closed(-1e8, 1e8));
        for (double a : t.vec_or_empty("angle_deg", n_thr, n_thr, Range::closed(-360.0, 360.0))) {
            st.angle_rad.push_back(a * kDeg);
        }
        out.thrust_script.push_back(st);
    }
    const auto by_time = [](const auto &a, const auto &b) { return a.at_s < b.at_s; };
    std::stable_sort(out.failures.begin(), out.failures.end(), by_time);
    std::stable_sort(out.thrust_script.begin(), out.thrust_script.end(), by_time);
}

} // namespace

const char *fault_action_name(FaultAction a)
{
    for (const auto &n : kActionNames) {
        if (n.second == a) {
            return n.first;
        }
    }
    return "?";
}

bool load_scenario(const std::string &path, const std::string &repo_root, Scenario &out,
                   std::string &err)
{
    err.clear();
    out = Scenario{};
    out.path = path;
    try {
        load(path, repo_root, out);
    } catch (const hfplant::Error &e) {
        err = e.what();
        return false;
    }
    return true;
}

} // namespace hfapp
