// Scenario loader: a schema walk over the hf_toml document. Every accepted table and key is
// listed here once (kTables); anything else is an error naming file, line and key.
#include "scenario.hpp"

#include "hf_toml.h"
#include "hf_vessel_load.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sys/stat.h>

namespace hfapp
{
namespace
{

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct TableSchema {
    const char *name;
    bool array; // [[name]] instead of [name]
    std::vector<const char *> keys;
};

const std::vector<TableSchema> kTables = {
    {"scenario",
     false,
     {"name", "description", "vessel", "mode", "duration_s", "dt_s", "meas_period_s",
      "reply_timeout_s", "seed", "sensor_noise"}},
    {"initial", false, {"pos_ned_m", "heading_deg", "vel_body_m_s", "yaw_rate_deg_s", "depth_m"}},
    {"setpoint", false, {"pos_ned_m", "heading_deg", "depth_m"}},
    {"track", false, {"accept_radius_m", "speed_m_s", "depth_m"}},
    {"environment", false, {}},
    {"environment.current", false, {"speed_m_s", "from_deg"}},
    {"environment.wind", false, {"speed_m_s", "from_deg"}},
    {"environment.waves",
     false,
     {"hs_m", "tp_s", "gamma", "from_deg", "first_order", "second_order", "components"}},
    {"waypoint", true, {"north_m", "east_m", "heading_deg"}},
    {"failure",
     true,
     {"at_s", "action", "thrusters", "power_group", "sensor", "angle_deg", "factor"}},
    {"thrust", true, {"at_s", "thrust_N", "angle_deg"}},
};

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

// Typed, range-checked access to one table. The first error wins; later calls are no-ops.
class Reader
{
  public:
    Reader(const hf_toml_doc_t &doc, const std::string &path, std::string &err)
        : doc_(doc), path_(path), err_(err)
    {
    }
    bool ok() const
    {
        return err_.empty();
    }
    void fail(int32_t t, const char *key, const std::string &what)
    {
        if (!ok()) {
            return;
        }
        const uint32_t line = key ? hf_toml_key_line(&doc_, t, key) : hf_toml_table_line(&doc_, t);
        std::string where = hf_toml_table_name(&doc_, t);
        if (hf_toml_table_aot_index(&doc_, t) >= 0) {
            where += "[" + std::to_string(hf_toml_table_aot_index(&doc_, t)) + "]";
        }
        if (key) {
            where += std::string(where.empty() ? "" : ".") + key;
        }
        err_ = path_ + (line ? ":" + std::to_string(line) : std::string()) + ": " + where + ": " +
               what;
    }
    bool has(int32_t t, const char *key) const
    {
        return t >= 0 && hf_toml_get(&doc_, t, key) != nullptr;
    }
    // A finite number in [lo, hi]; `required` or else `def` when absent.
    double num(int32_t t, const char *key, bool required, double def, double lo, double hi)
    {
        if (!ok()) {
            return def;
        }
        if (!has(t, key)) {
            if (required) {
                fail(t, nullptr, std::string("missing key '") + key + "'");
            }
            return def;
        }
        double v = 0.0;
        if (hf_toml_get_number(&doc_, t, key, &v) != HF_TOML_OK) {
            fail(t, key, "must be a number");
            return def;
        }
        if (!std::isfinite(v)) {
            fail(t, key, "must be finite");
            return def;
        }
        if (v < lo || v > hi) {
            char buf[160];
            std::snprintf(buf, sizeof buf, "%g out of range [%g, %g]", v, lo, hi);
            fail(t, key, buf);
            return def;
        }
        return v;
    }
    std::string str(int32_t t, const char *key, bool required, const std::string &def)
    {
        if (!ok() || !has(t, key)) {
            if (ok() && required) {
                fail(t, nullptr, std::string("missing key '") + key + "'");
            }
            return def;
        }
        const char *s = nullptr;
        if (hf_toml_get_string(&doc_, t, key, &s) != HF_TOML_OK) {
            fail(t, key, "must be a string");
            return def;
        }
        return s;
    }
    bool boolean(int32_t t, const char *key, bool def)
    {
        if (!ok() || !has(t, key)) {
            return def;
        }
        bool b = def;
        if (hf_toml_get_bool(&doc_, t, key, &b) != HF_TOML_OK) {
            fail(t, key, "must be true or false");
        }
        return b;
    }
    // An array of finite numbers in [lo, hi] with n_min..n_max elements.
    std::vector<double> arr(int32_t t, const char *key, bool required, size_t n_min, size_t n_max,
                            double lo, double hi)
    {
        std::vector<double> out;
        if (!ok() || !has(t, key)) {
            if (ok() && required) {
                fail(t, nullptr, std::string("missing key '") + key + "'");
            }
            return out;
        }
        const double *v = nullptr;
        uint32_t n = 0;
        if (hf_toml_get_array(&doc_, t, key, &v, &n) != HF_TOML_OK) {
            fail(t, key, "must be an array of numbers");
            return out;
        }
        if (n < n_min || n > n_max) {
            fail(t, key,
                 "has " + std::to_string(n) + " elements, expected " +
                     (n_min == n_max ? std::to_string(n_min)
                                     : std::to_string(n_min) + ".." + std::to_string(n_max)));
            return out;
        }
        for (uint32_t i = 0; i < n; ++i) {
            if (!std::isfinite(v[i]) || v[i] < lo || v[i] > hi) {
                char buf[160];
                std::snprintf(buf, sizeof buf, "element %u = %g not finite or out of [%g, %g]", i,
                              v[i], lo, hi);
                fail(t, key, buf);
                return {};
            }
            out.push_back(v[i]);
        }
        return out;
    }

  private:
    const hf_toml_doc_t &doc_;
    const std::string &path_;
    std::string &err_;
};

// Refuse tables and keys that no schema entry names.
void check_schema(const hf_toml_doc_t &doc, Reader &rd)
{
    const uint32_t nt = hf_toml_table_count(&doc);
    for (uint32_t ti = 0; ti < nt && rd.ok(); ++ti) {
        const auto t = static_cast<int32_t>(ti);
        const std::string name = hf_toml_table_name(&doc, t);
        const bool is_aot = hf_toml_table_aot_index(&doc, t) >= 0;
        const TableSchema *schema = nullptr;
        if (!name.empty()) {
            for (const auto &s : kTables) {
                if (name == s.name && s.array == is_aot) {
                    schema = &s;
                }
            }
            if (!schema) {
                rd.fail(t, nullptr,
                        is_aot ? "unknown array of tables"
                               : "unknown table (see docs/scenarios.md)");
                return;
            }
        }
        const uint32_t nk = hf_toml_key_count(&doc, t);
        for (uint32_t k = 0; k < nk; ++k) {
            const char *key = hf_toml_key_at(&doc, t, k, nullptr);
            const bool known =
                schema && std::any_of(schema->keys.begin(), schema->keys.end(),
                                      [&](const char *s) { return std::string(s) == key; });
            if (!known) {
                rd.fail(t, key, "unknown key");
                return;
            }
        }
    }
}

const std::pair<const char *, FaultAction> kActionNames[] = {
    {"fail", FaultAction::Fail},
    {"recover", FaultAction::Recover},
    {"stick_angle", FaultAction::StickAngle},
    {"derate", FaultAction::Derate},
    {"sensor_dropout", FaultAction::SensorDropout},
    {"stuck_command", FaultAction::StuckCommand},
    {"feedback_lost", FaultAction::FeedbackLost},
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

double angle_deg(Reader &rd, int32_t t, const char *key, bool required, double def_rad)
{
    return rd.num(t, key, required, def_rad / kDeg, -360.0, 360.0) * kDeg;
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
    // About 100 KB: on the heap, not on the stack (hf_toml.h).
    auto doc = std::make_unique<hf_toml_doc_t>();
    char perr[512];
    if (hf_toml_load(doc.get(), path.c_str(), perr, sizeof perr) != HF_TOML_OK) {
        err = perr;
        return false;
    }
    Reader rd(*doc, path, err);
    check_schema(*doc, rd);
    if (!rd.ok()) {
        return false;
    }

    const int32_t ts = hf_toml_table(doc.get(), "scenario");
    if (ts < 0) {
        err = path + ": missing table [scenario]";
        return false;
    }
    out.name = rd.str(ts, "name", true, "");
    out.description = rd.str(ts, "description", false, "");
    const std::string vessel = rd.str(ts, "vessel", true, "");
    const std::string mode = rd.str(ts, "mode", true, "dp");
    out.duration_s = rd.num(ts, "duration_s", true, 0.0, 1e-3, 1e7);
    out.dt_s = rd.num(ts, "dt_s", false, out.dt_s, 1e-4, 1.0);
    out.meas_period_s = rd.num(ts, "meas_period_s", false, out.meas_period_s, 1e-4, 60.0);
    out.reply_timeout_s = rd.num(ts, "reply_timeout_s", false, out.reply_timeout_s, 1e-3, 3600.0);
    const double seed = rd.num(ts, "seed", false, 1.0, 0.0, 4294967295.0);
    if (seed != std::floor(seed)) {
        rd.fail(ts, "seed", "must be an integer");
    }
    out.seed = static_cast<uint64_t>(seed);
    out.sensor_noise = rd.boolean(ts, "sensor_noise", true);
    if (!rd.ok()) {
        return false;
    }
    if (mode == "dp") {
        out.mode = Mode::Dp;
    } else if (mode == "track") {
        out.mode = Mode::Track;
    } else {
        rd.fail(ts, "mode", "must be \"dp\" or \"track\", got \"" + mode + "\"");
        return false;
    }
    // The measurement period must hold a whole number of plant steps.
    const double ratio = out.meas_period_s / out.dt_s;
    if (std::fabs(ratio - std::round(ratio)) > 1e-6 * ratio || std::round(ratio) < 1.0) {
        rd.fail(ts, "meas_period_s", "must be a positive whole multiple of dt_s");
        return false;
    }
    const std::string cand1 =
        vessel.empty() || vessel[0] == '/' ? vessel : dir_of(path) + "/" + vessel;
    const std::string cand2 = repo_root.empty() ? cand1 : repo_root + "/" + vessel;
    if (file_exists(cand1)) {
        out.vessel_path = cand1;
    } else if (vessel[0] != '/' && file_exists(cand2)) {
        out.vessel_path = cand2;
    } else {
        rd.fail(ts, "vessel",
                "file '" + vessel + "' not found (relative to the scenario's folder or the repo)");
        return false;
    }
    char verr[512];
    if (hf_vessel_load(out.vessel_path.c_str(), &out.vessel, nullptr, verr, sizeof verr) != HF_OK) {
        err = path + ": vessel '" + vessel + "': " + verr;
        return false;
    }
    const uint32_t n_thr = out.vessel.n_thrusters;

    const int32_t ti = hf_toml_table(doc.get(), "initial");
    if (ti >= 0) {
        const auto p = rd.arr(ti, "pos_ned_m", false, 2, 2, -1e7, 1e7);
        if (p.size() == 2) {
            out.initial_pose[0] = p[0];
            out.initial_pose[1] = p[1];
        }
        out.initial_pose[2] = angle_deg(rd, ti, "heading_deg", false, 0.0);
        const auto v = rd.arr(ti, "vel_body_m_s", false, 2, 2, -50.0, 50.0);
        if (v.size() == 2) {
            out.initial_vel[0] = v[0];
            out.initial_vel[1] = v[1];
        }
        out.initial_vel[2] = rd.num(ti, "yaw_rate_deg_s", false, 0.0, -360.0, 360.0) * kDeg;
        out.initial_depth_m = rd.num(ti, "depth_m", false, 0.0, 0.0, 11000.0);
    }

    const int32_t tsp = hf_toml_table(doc.get(), "setpoint");
    if (out.mode == Mode::Dp) {
        if (tsp < 0) {
            err = path + ": mode \"dp\" needs a [setpoint] table";
            return false;
        }
        const auto p = rd.arr(tsp, "pos_ned_m", true, 2, 2, -1e7, 1e7);
        if (p.size() == 2) {
            out.setpoint_ned_m = {p[0], p[1]};
        }
        out.setpoint_heading_rad = angle_deg(rd, tsp, "heading_deg", true, 0.0);
        out.setpoint_depth_m = rd.num(tsp, "depth_m", false, 0.0, 0.0, 11000.0);
    }

    const uint32_t nw = hf_toml_aot_len(doc.get(), "waypoint");
    if (out.mode == Mode::Track) {
        const int32_t tt = hf_toml_table(doc.get(), "track");
        if (tt >= 0) {
            out.accept_radius_m =
                rd.num(tt, "accept_radius_m", false, out.accept_radius_m, 0.01, 1e4);
            out.track_speed_m_s = rd.num(tt, "speed_m_s", false, 0.0, 0.0, 50.0);
            out.track_depth_m = rd.num(tt, "depth_m", false, 0.0, 0.0, 11000.0);
        }
        if (nw < 2 || nw > static_cast<uint32_t>(kMaxWaypoints)) {
            err = path + ": mode \"track\" needs 2.." + std::to_string(kMaxWaypoints) +
                  " [[waypoint]] tables, found " + std::to_string(nw);
            return false;
        }
    } else if (nw > 0) {
        rd.fail(hf_toml_aot_at(doc.get(), "waypoint", 0), nullptr, "waypoints need mode \"track\"");
        return false;
    }
    for (uint32_t k = 0; k < nw && rd.ok(); ++k) {
        const int32_t t = hf_toml_aot_at(doc.get(), "waypoint", k);
        Waypoint w;
        w.north_m = rd.num(t, "north_m", true, 0.0, -1e7, 1e7);
        w.east_m = rd.num(t, "east_m", true, 0.0, -1e7, 1e7);
        w.heading_rad = angle_deg(rd, t, "heading_deg", true, 0.0);
        out.waypoints.push_back(w);
    }

    const int32_t tc = hf_toml_table(doc.get(), "environment.current");
    if (tc >= 0) {
        out.env.current.speed_m_s = rd.num(tc, "speed_m_s", true, 0.0, 0.0, 10.0);
        out.env.current.from_rad = angle_deg(rd, tc, "from_deg", true, 0.0);
    }
    const int32_t tw = hf_toml_table(doc.get(), "environment.wind");
    if (tw >= 0) {
        out.env.wind.speed_m_s = rd.num(tw, "speed_m_s", true, 0.0, 0.0, 100.0);
        out.env.wind.from_rad = angle_deg(rd, tw, "from_deg", true, 0.0);
    }
    const int32_t twv = hf_toml_table(doc.get(), "environment.waves");
    if (twv >= 0) {
        out.env.waves.hs_m = rd.num(twv, "hs_m", true, 0.0, 0.0, 30.0);
        out.env.waves.tp_s = rd.num(twv, "tp_s", true, 8.0, 1.0, 40.0);
        out.env.waves.gamma = rd.num(twv, "gamma", false, 1.0, 1.0, 10.0);
        out.env.waves.from_rad = angle_deg(rd, twv, "from_deg", true, 0.0);
        out.env.waves.first_order = rd.boolean(twv, "first_order", true);
        out.env.waves.second_order = rd.str(twv, "second_order", false, "full");
        out.env.waves.components =
            static_cast<int>(rd.num(twv, "components", false, 50.0, 1.0, 400.0));
        const std::string so = out.env.waves.second_order;
        if (rd.ok() && so != "full" && so != "newman" && so != "none") {
            rd.fail(twv, "second_order",
                    "must be \"full\", \"newman\" or \"none\", got \"" + so + "\"");
        }
    }

    const uint32_t nf = hf_toml_aot_len(doc.get(), "failure");
    for (uint32_t k = 0; k < nf && rd.ok(); ++k) {
        const int32_t t = hf_toml_aot_at(doc.get(), "failure", k);
        Fault f;
        f.line = hf_toml_table_line(doc.get(), t);
        f.at_s = rd.num(t, "at_s", true, 0.0, 0.0, 1e7);
        const std::string action = rd.str(t, "action", true, "fail");
        if (!parse_action(action, f.action)) {
            rd.fail(t, "action",
                    "must be one of fail, recover, stick_angle, derate, stuck_command, "
                    "feedback_lost, sensor_dropout; got \"" +
                        action + "\"");
            break;
        }
        if (f.action == FaultAction::StickAngle) {
            f.value = angle_deg(rd, t, "angle_deg", false, std::nan(""));
        } else if (f.action == FaultAction::Derate) {
            f.value = rd.num(t, "factor", true, 1.0, 0.0, 1.0);
        }
        if (rd.has(t, "sensor")) {
            const std::string sensor = rd.str(t, "sensor", true, "");
            if (!parse_sensor(sensor, f.sensor)) {
                rd.fail(
                    t, "sensor",
                    "must be one of position, heading, velocity, yaw_rate, depth, wind; got \"" +
                        sensor + "\"");
                break;
            }
        }
        const bool by_ids = rd.has(t, "thrusters");
        const bool by_group = rd.has(t, "power_group");
        const bool sensor_action = f.action == FaultAction::SensorDropout ||
                                   (f.action == FaultAction::Recover && f.sensor != Sensor::None);
        if (sensor_action) {
            if (f.sensor == Sensor::None || by_ids || by_group) {
                rd.fail(t, nullptr,
                        "a sensor action needs 'sensor' and no 'thrusters' or 'power_group'");
            }
        } else if (f.sensor != Sensor::None) {
            rd.fail(t, "sensor", "only for action sensor_dropout or recover");
        } else if (by_ids == by_group) {
            rd.fail(t, nullptr, "give exactly one of 'thrusters' (ids) or 'power_group'");
        } else if (by_ids) {
            for (double id : rd.arr(t, "thrusters", true, 1, kMaxThrusters, -1e6, 1e6)) {
                uint32_t i = 0;
                while (i < n_thr && static_cast<double>(out.vessel.thr[i].id) != id) {
                    ++i;
                }
                if (i == n_thr) {
                    char buf[96];
                    std::snprintf(buf, sizeof buf, "no thruster with id %g in the vessel file", id);
                    rd.fail(t, "thrusters", buf);
                    break;
                }
                f.thruster_mask |= 1u << i;
            }
        } else {
            const double g = rd.num(t, "power_group", true, 0.0, -1e6, 1e6);
            f.power_group = static_cast<int32_t>(g);
            for (uint32_t i = 0; i < n_thr; ++i) {
                if (static_cast<double>(out.vessel.thr[i].power_group) == g) {
                    f.thruster_mask |= 1u << i;
                }
            }
            if (rd.ok() && f.thruster_mask == 0) {
                rd.fail(t, "power_group",
                        "no thruster of the vessel is in power group " +
                            std::to_string(f.power_group));
            }
        }
        out.failures.push_back(f);
    }

    const uint32_t ns = hf_toml_aot_len(doc.get(), "thrust");
    for (uint32_t k = 0; k < ns && rd.ok(); ++k) {
        const int32_t t = hf_toml_aot_at(doc.get(), "thrust", k);
        ThrustStep s;
        s.line = hf_toml_table_line(doc.get(), t);
        s.at_s = rd.num(t, "at_s", true, 0.0, 0.0, 1e7);
        // one value per thruster, in vessel-file order
        s.thrust_N = rd.arr(t, "thrust_N", true, n_thr, n_thr, -1e8, 1e8);
        for (double a : rd.arr(t, "angle_deg", false, n_thr, n_thr, -360.0, 360.0)) {
            s.angle_rad.push_back(a * kDeg);
        }
        out.thrust_script.push_back(s);
    }
    if (!rd.ok()) {
        return false;
    }
    const auto by_time = [](const auto &a, const auto &b) { return a.at_s < b.at_s; };
    std::stable_sort(out.failures.begin(), out.failures.end(), by_time);
    std::stable_sort(out.thrust_script.begin(), out.thrust_script.end(), by_time);
    return true;
}

} // namespace hfapp
