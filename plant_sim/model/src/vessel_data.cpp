// Vessel file -> VesselData: thrusters by the firmware loader, [plant.*] read here.
#include "hfplant/vessel_data.hpp"

#include "hf_toml.h"
#include "hf_vessel_load.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <memory>
#include <set>

namespace hfplant
{

namespace
{

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

double interp1(const std::vector<double> &x, const std::vector<double> &y, double xv)
{
    auto it = std::upper_bound(x.begin(), x.end(), xv);
    if (it == x.begin()) {
        return y.front();
    }
    if (it == x.end()) {
        return y.back();
    }
    const std::size_t i = static_cast<std::size_t>(it - x.begin());
    const double t = (xv - x[i - 1]) / (x[i] - x[i - 1]);
    return y[i - 1] + t * (y[i] - y[i - 1]);
}

/// Reads one [plant.*] table with every key checked.
class TableReader
{
  public:
    TableReader(const hf_toml_doc_t *doc, const std::string &name, bool required)
        : doc_(doc), name_(name)
    {
        t_ = hf_toml_table(doc, name.c_str());
        if (t_ < 0 && required) {
            throw Error(std::string(doc->source) + ": missing table [" + name + "]");
        }
    }
    bool present() const
    {
        return t_ >= 0;
    }

    std::string where(const char *key) const
    {
        const uint32_t line = t_ >= 0 ? hf_toml_key_line(doc_, t_, key) : 0;
        std::string s = doc_->source;
        if (line > 0) {
            s += ":" + std::to_string(line);
        }
        return s + ": [" + name_ + "] " + key;
    }

    double num(const char *key, double lo, double hi, bool required = true, double dflt = 0.0)
    {
        used_.insert(key);
        double v = dflt;
        if (t_ < 0) {
            if (required) {
                throw Error(where(key) + ": missing");
            }
            return v;
        }
        const hf_toml_status_t st = hf_toml_get_number(doc_, t_, key, &v);
        if (st == HF_TOML_E_MISSING) {
            if (required) {
                throw Error(where(key) + ": missing");
            }
            return dflt;
        }
        if (st != HF_TOML_OK) {
            throw Error(where(key) + ": must be a number");
        }
        if (!std::isfinite(v)) {
            throw Error(where(key) + ": must be finite (got " + std::to_string(v) + ")");
        }
        if (v < lo || v > hi) {
            throw Error(where(key) + ": out of range [" + std::to_string(lo) + ", " +
                        std::to_string(hi) + "] (got " + std::to_string(v) + ")");
        }
        return v;
    }

    std::vector<double> arr(const char *key, std::size_t min_len, double lo, double hi,
                            bool required = true)
    {
        used_.insert(key);
        std::vector<double> out;
        if (t_ < 0) {
            if (required) {
                throw Error(where(key) + ": missing");
            }
            return out;
        }
        const double *vals = nullptr;
        uint32_t n = 0;
        const hf_toml_status_t st = hf_toml_get_array(doc_, t_, key, &vals, &n);
        if (st == HF_TOML_E_MISSING && !required) {
            return out;
        }
        if (st != HF_TOML_OK) {
            throw Error(where(key) +
                        (st == HF_TOML_E_MISSING ? ": missing" : ": must be an array of numbers"));
        }
        if (n < min_len) {
            throw Error(where(key) + ": needs at least " + std::to_string(min_len) + " values");
        }
        for (uint32_t i = 0; i < n; ++i) {
            if (!std::isfinite(vals[i]) || vals[i] < lo || vals[i] > hi) {
                throw Error(where(key) + "[" + std::to_string(i) + "]: must be finite and in [" +
                            std::to_string(lo) + ", " + std::to_string(hi) + "]");
            }
            out.push_back(vals[i]);
        }
        return out;
    }

    bool flag(const char *key, bool dflt)
    {
        used_.insert(key);
        bool b = dflt;
        if (t_ < 0) {
            return b;
        }
        const hf_toml_status_t st = hf_toml_get_bool(doc_, t_, key, &b);
        if (st == HF_TOML_E_MISSING) {
            return dflt;
        }
        if (st != HF_TOML_OK) {
            throw Error(where(key) + ": must be true or false");
        }
        return b;
    }

    std::string str(const char *key)
    {
        used_.insert(key);
        const char *s = nullptr;
        if (t_ < 0 || hf_toml_get_string(doc_, t_, key, &s) != HF_TOML_OK) {
            throw Error(where(key) + ": missing or not a string");
        }
        return s;
    }

    /// Refuse keys that were not read (typos do not pass silently).
    void finish() const
    {
        if (t_ < 0) {
            return;
        }
        const uint32_t n = hf_toml_key_count(doc_, t_);
        for (uint32_t i = 0; i < n; ++i) {
            uint32_t line = 0;
            const char *k = hf_toml_key_at(doc_, t_, i, &line);
            if (k && !used_.count(k)) {
                throw Error(std::string(doc_->source) + ":" + std::to_string(line) + ": [" + name_ +
                            "] " + k + ": unknown key");
            }
        }
    }

  private:
    const hf_toml_doc_t *doc_;
    std::string name_;
    int32_t t_ = -1;
    std::set<std::string> used_;
};

void check_increasing(const std::vector<double> &x, const std::string &what)
{
    for (std::size_t i = 1; i < x.size(); ++i) {
        if (!(x[i] > x[i - 1])) {
            throw Error(what + ": must be strictly increasing");
        }
    }
}

void same_len(std::initializer_list<const std::vector<double> *> v, std::size_t n,
              const std::string &what)
{
    for (auto *p : v) {
        if (p->size() != n) {
            throw Error(what + ": all arrays must have " + std::to_string(n) + " values");
        }
    }
}

CoeffTable read_coeffs(TableReader &t, const std::string &what)
{
    CoeffTable c;
    std::vector<double> a = t.arr("angle_deg", 2, 0.0, 180.0);
    check_increasing(a, t.where("angle_deg"));
    if (a.front() != 0.0 || a.back() != 180.0) {
        throw Error(t.where("angle_deg") + ": must run from 0 to 180");
    }
    for (double &x : a) {
        x *= kDeg;
    }
    c.gamma_rad = a;
    c.cx = t.arr("cx", 2, -10.0, 10.0);
    c.cy = t.arr("cy", 2, -10.0, 10.0);
    c.cn = t.arr("cn", 2, -10.0, 10.0);
    same_len({&c.cx, &c.cy, &c.cn}, a.size(), what);
    return c;
}

} // namespace

void CoeffTable::eval(double g, double &cx_out, double &cy_out, double &cn_out) const
{
    if (gamma_rad.empty() || !std::isfinite(g)) {
        cx_out = cy_out = cn_out = 0.0;
        return;
    }
    double a = std::remainder(g, 2.0 * kPi);
    double s = 1.0;
    if (a < 0.0) {
        a = -a;
        s = -1.0;
    }
    cx_out = interp1(gamma_rad, cx, a);
    cy_out = s * interp1(gamma_rad, cy, a);
    cn_out = s * interp1(gamma_rad, cn, a);
}

void validate(const VesselData &d)
{
    if (d.vessel.n_thrusters == 0 || d.vessel.n_thrusters > HF_MAX_THRUSTERS) {
        throw Error(d.source + ": thruster count out of range");
    }
    if (d.kind == VesselKind::Tanker3) {
        const TankerParams &p = d.tanker;
        for (double v : {p.length_m, p.beam_m, p.draft_m, p.mass_kg, p.iz_kg_m2, p.rho_water_kg_m3,
                         p.rho_air_kg_m3}) {
            if (!(v > 0.0) || !std::isfinite(v)) {
                throw Error(d.source +
                            ": tanker dimensions, mass, inertia and densities must be > 0");
            }
        }
        for (double v : {p.x_udot, p.y_vdot, p.n_rdot, p.x_u, p.y_v, p.n_r}) {
            if (!(v <= 0.0)) {
                throw Error(d.source + ": tanker added-mass and damping derivatives must be <= 0");
            }
        }
    } else {
        const RovParams &p = d.rov;
        if (!(p.mass_kg > 0.0) || !(p.iz_kg_m2 > 0.0)) {
            throw Error(d.source + ": rov mass and inertia must be > 0");
        }
        for (double v : {p.x_udot, p.y_vdot, p.z_wdot, p.n_rdot, p.x_u, p.y_v, p.z_w, p.n_r, p.x_uu,
                         p.y_vv, p.z_ww, p.n_rr}) {
            if (!(v <= 0.0) || !std::isfinite(v)) {
                throw Error(d.source + ": rov added-mass and damping derivatives must be <= 0");
            }
        }
    }
    const SensorParams &s = d.sensors;
    if (!(s.pos_rate_hz > 0.0) || !(s.heading_rate_hz > 0.0)) {
        throw Error(d.source + ": sensor rates must be > 0");
    }
}

VesselData load_vessel_data(const std::string &path)
{
    auto doc = std::make_unique<hf_toml_doc_t>();
    char err[512] = {0};
    if (hf_toml_load(doc.get(), path.c_str(), err, sizeof err) != HF_TOML_OK) {
        throw Error(err);
    }
    VesselData d;
    d.source = path;
    hf_vessel_extra_t extra{};
    if (hf_vessel_from_toml(doc.get(), &d.vessel, &extra, err, sizeof err) != HF_OK) {
        throw Error(err);
    }

    TableReader top(doc.get(), "plant", true);
    const std::string model = top.str("model");
    if (model == "tanker3") {
        d.kind = VesselKind::Tanker3;
    } else if (model == "rov4") {
        d.kind = VesselKind::Rov4;
    } else {
        throw Error(top.where("model") + ": must be \"tanker3\" or \"rov4\" (got \"" + model +
                    "\")");
    }
    const double rho_w = top.num("rho_water_kg_m3", 900.0, 1100.0);
    const double rho_a = top.num("rho_air_kg_m3", 0.5, 2.0, d.kind == VesselKind::Tanker3, 1.226);
    top.finish();

    const double big = 1e20;
    TableReader hull(doc.get(), "plant.hull", true);
    if (d.kind == VesselKind::Tanker3) {
        TankerParams &p = d.tanker;
        p.rho_water_kg_m3 = rho_w;
        p.rho_air_kg_m3 = rho_a;
        p.length_m = d.vessel.length_m;
        p.beam_m = extra.beam_m;
        p.draft_m = extra.draft_m;
        if (!(p.beam_m > 0.0) || !(p.draft_m > 0.0)) {
            throw Error(d.source + ": [vessel] beam_m and draft_m are required for the tanker");
        }
        p.mass_kg = hull.num("mass_kg", 1.0, big);
        p.xg_m = hull.num("xg_m", -0.5 * p.length_m, 0.5 * p.length_m);
        p.iz_kg_m2 = hull.num("iz_kg_m2", 1.0, big);
        p.x_udot = hull.num("x_udot", -big, 0.0);
        p.y_vdot = hull.num("y_vdot", -big, 0.0);
        p.y_rdot = hull.num("y_rdot", -big, big);
        p.n_rdot = hull.num("n_rdot", -big, 0.0);
        p.x_u = hull.num("x_u", -big, 0.0);
        p.y_v = hull.num("y_v", -big, 0.0);
        p.y_r = hull.num("y_r", -big, big);
        p.n_v = hull.num("n_v", -big, big);
        p.n_r = hull.num("n_r", -big, 0.0);
        hull.finish();
        TableReader cur(doc.get(), "plant.current", true);
        p.current = read_coeffs(cur, cur.where("cx/cy/cn"));
        p.cy_crossflow = cur.num("cy_crossflow", 0.0, 5.0);
        cur.finish();
        TableReader wind(doc.get(), "plant.wind", true);
        p.wind = read_coeffs(wind, wind.where("cx/cy/cn"));
        p.wind_af_m2 = wind.num("af_m2", 0.0, 1e6);
        p.wind_as_m2 = wind.num("as_m2", 0.0, 1e6);
        wind.finish();
    } else {
        RovParams &p = d.rov;
        p.rho_water_kg_m3 = rho_w;
        p.mass_kg = hull.num("mass_kg", 1e-3, big);
        p.iz_kg_m2 = hull.num("iz_kg_m2", 1e-6, big);
        p.x_udot = hull.num("x_udot", -big, 0.0);
        p.y_vdot = hull.num("y_vdot", -big, 0.0);
        p.z_wdot = hull.num("z_wdot", -big, 0.0);
        p.n_rdot = hull.num("n_rdot", -big, 0.0);
        p.x_u = hull.num("x_u", -big, 0.0);
        p.y_v = hull.num("y_v", -big, 0.0);
        p.z_w = hull.num("z_w", -big, 0.0);
        p.n_r = hull.num("n_r", -big, 0.0);
        p.x_uu = hull.num("x_uu", -big, 0.0);
        p.y_vv = hull.num("y_vv", -big, 0.0);
        p.z_ww = hull.num("z_ww", -big, 0.0);
        p.n_rr = hull.num("n_rr", -big, 0.0);
        p.net_buoyancy_N = hull.num("net_buoyancy_N", -1e9, 1e9);
        hull.finish();
    }

    TableReader drift(doc.get(), "plant.drift", false);
    if (drift.present()) {
        DriftParams &q = d.drift;
        q.omega_rad_s = drift.arr("omega_rad_s", 2, 0.0, 100.0);
        check_increasing(q.omega_rad_s, drift.where("omega_rad_s"));
        q.dx_N_m2 = drift.arr("dx_N_m2", 2, -big, big);
        q.dy_N_m2 = drift.arr("dy_N_m2", 2, -big, big);
        q.dn_Nm_m2 = drift.arr("dn_Nm_m2", 2, -big, big);
        same_len({&q.dx_N_m2, &q.dy_N_m2, &q.dn_Nm_m2}, q.omega_rad_s.size(),
                 drift.where("dx/dy/dn"));
        std::vector<double> h = drift.arr("heading_deg", 2, 0.0, 180.0);
        check_increasing(h, drift.where("heading_deg"));
        if (h.front() != 0.0 || h.back() != 180.0) {
            throw Error(drift.where("heading_deg") + ": must run from 0 to 180");
        }
        for (double &x : h) {
            x *= kDeg;
        }
        q.psi_rad = h;
        q.hx = drift.arr("hx", 2, -10.0, 10.0);
        q.hy = drift.arr("hy", 2, -10.0, 10.0);
        q.hn = drift.arr("hn", 2, -10.0, 10.0);
        same_len({&q.hx, &q.hy, &q.hn}, h.size(), drift.where("hx/hy/hn"));
        q.qtf_length_m = drift.num("qtf_length_m", 0.0, 1e4);
        q.qtf_lag_s = drift.num("qtf_lag_s", -1e3, 1e3);
        drift.finish();
    }

    TableReader rao(doc.get(), "plant.rao", false);
    d.rao.length_m = rao.num("length_m", 0.0, 1e4, false, d.vessel.length_m);
    d.rao.beam_m = rao.num("beam_m", 0.0, 1e4, false, extra.beam_m);
    d.rao.draft_m = rao.num("draft_m", 0.0, 1e4, false, extra.draft_m);
    d.rao.yaw_gain = rao.num("yaw_gain", 0.0, 100.0, false, 0.0);
    rao.finish();

    TableReader sen(doc.get(), "plant.sensors", true);
    SensorParams &s = d.sensors;
    std::vector<double> ant = sen.arr("antenna_m", 3, -1e4, 1e4);
    if (ant.size() != 3) {
        throw Error(sen.where("antenna_m") + ": needs 3 values [x, y, z]");
    }
    for (std::size_t i = 0; i < 3; ++i) {
        s.antenna_m[i] = ant[i];
    }
    s.pos_rate_hz = sen.num("pos_rate_hz", 1e-3, 1e3);
    s.heading_rate_hz = sen.num("heading_rate_hz", 1e-3, 1e3);
    s.pos_sigma_m = sen.num("pos_sigma_m", 0.0, 1e3);
    s.pos_gm_sigma_m = sen.num("pos_gm_sigma_m", 0.0, 1e3);
    s.pos_gm_tau_s = sen.num("pos_gm_tau_s", 1e-3, 1e6);
    s.pos_dropout_rate_hz = sen.num("pos_dropout_rate_hz", 0.0, 10.0);
    s.pos_dropout_mean_s = sen.num("pos_dropout_mean_s", 0.0, 1e5);
    s.heading_sigma_rad = sen.num("heading_sigma_deg", 0.0, 90.0) * kDeg;
    s.yaw_rate_sigma_rad_s = sen.num("yaw_rate_sigma_deg_s", 0.0, 90.0) * kDeg;
    s.vel_sigma_m_s = sen.num("vel_sigma_m_s", 0.0, 100.0);
    s.depth_sigma_m = sen.num("depth_sigma_m", 0.0, 100.0, false, 0.0);
    s.wind_sigma_m_s = sen.num("wind_sigma_m_s", 0.0, 100.0, false, 0.0);
    s.has_vel = sen.flag("has_vel", true);
    s.has_depth = sen.flag("has_depth", d.kind == VesselKind::Rov4);
    s.has_wind = sen.flag("has_wind", d.kind == VesselKind::Tanker3);
    sen.finish();

    // unknown [plant.*] tables
    static const std::set<std::string> known = {"plant",        "plant.hull",  "plant.current",
                                                "plant.wind",   "plant.drift", "plant.rao",
                                                "plant.sensors"};
    for (uint32_t t = 0; t < hf_toml_table_count(doc.get()); ++t) {
        const char *nm = hf_toml_table_name(doc.get(), static_cast<int32_t>(t));
        if (nm && std::string(nm).rfind("plant", 0) == 0 &&
            (std::string(nm) == "plant" || std::string(nm).rfind("plant.", 0) == 0) &&
            !known.count(nm)) {
            throw Error(std::string(doc->source) + ":" +
                        std::to_string(hf_toml_table_line(doc.get(), static_cast<int32_t>(t))) +
                        ": unknown table [" + nm + "]");
        }
    }
    validate(d);
    return d;
}

} // namespace hfplant
