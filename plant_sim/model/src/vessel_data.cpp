// Vessel file -> VesselData: [vessel] and [[thruster]] by the plant's vessel-file reader
// (vessel_file.hpp), the [plant.*] tables read and checked here.
#include "hfplant/vessel_data.hpp"

#include "hfplant/toml_reader.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <set>

namespace hfplant
{

namespace
{

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr std::size_t kAnyLen = std::numeric_limits<std::size_t>::max();
const char *const kDoc = "docs/plant-model.md";

/// The [plant] tables and their keys (plant.hull: the union of both models; each model's
/// reader refuses the other's keys with TableReader::finish()).
const std::vector<TableSchema> &plant_schema()
{
    static const std::vector<TableSchema> s = [] {
        std::vector<TableSchema> v = vessel_file_schema();
        v.push_back({"plant", false, {"model", "rho_water_kg_m3", "rho_air_kg_m3"}});
        v.push_back({"plant.hull",
                     false,
                     {"mass_kg", "xg_m", "iz_kg_m2", "x_udot", "y_vdot", "y_rdot", "z_wdot",
                      "n_rdot", "x_u", "y_v", "y_r", "n_v", "z_w", "n_r", "x_uu", "y_vv", "z_ww",
                      "n_rr", "net_buoyancy_N"}});
        v.push_back({"plant.current", false, {"angle_deg", "cx", "cy", "cn", "cy_crossflow"}});
        v.push_back({"plant.wind", false, {"angle_deg", "cx", "cy", "cn", "af_m2", "as_m2"}});
        v.push_back({"plant.drift",
                     false,
                     {"omega_rad_s", "dx_N_m2", "dy_N_m2", "dn_Nm_m2", "heading_deg", "hx", "hy",
                      "hn", "qtf_length_m", "qtf_lag_s"}});
        v.push_back({"plant.rao", false, {"length_m", "beam_m", "draft_m", "yaw_gain"}});
        v.push_back({"plant.sensors",
                     false,
                     {"antenna_m", "pos_rate_hz", "heading_rate_hz", "pos_sigma_m",
                      "pos_gm_sigma_m", "pos_gm_tau_s", "pos_dropout_rate_hz", "pos_dropout_mean_s",
                      "heading_sigma_deg", "yaw_rate_sigma_deg_s", "vel_sigma_m_s", "depth_sigma_m",
                      "wind_sigma_m_s", "has_vel", "has_depth", "has_wind"}});
        return v;
    }();
    return s;
}

Range in(double lo, double hi)
{
    return Range::closed(lo, hi);
}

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

CoeffTable read_coeffs(const TableReader &t, const std::string &what)
{
    CoeffTable c;
    std::vector<double> a = t.vec("angle_deg", 2, kAnyLen, in(0.0, 180.0));
    check_increasing(a, t.where("angle_deg"));
    if (a.front() != 0.0 || a.back() != 180.0) {
        throw Error(t.where("angle_deg") + ": must run from 0 to 180");
    }
    for (double &x : a) {
        x *= kDeg;
    }
    c.gamma_rad = a;
    c.cx = t.vec("cx", 2, kAnyLen, in(-10.0, 10.0));
    c.cy = t.vec("cy", 2, kAnyLen, in(-10.0, 10.0));
    c.cn = t.vec("cn", 2, kAnyLen, in(-10.0, 10.0));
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
    if (d.vessel.thrusters.empty() || d.vessel.thrusters.size() > kMaxThrusters) {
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
    const TomlFile f(path, kDoc);
    VesselData d;
    d.source = path;
    d.vessel = read_vessel_file(f);
    f.check_schema(plant_schema());
    const VesselFile &vf = d.vessel;

    const TableReader top = f.need_table("plant");
    const std::string model = top.str("model");
    if (model == "tanker3") {
        d.kind = VesselKind::Tanker3;
    } else if (model == "rov4") {
        d.kind = VesselKind::Rov4;
    } else {
        top.fail("model", "must be \"tanker3\" or \"rov4\" (got \"" + model + "\")");
    }
    const double rho_w = top.num("rho_water_kg_m3", in(900.0, 1100.0));
    const double rho_a = d.kind == VesselKind::Tanker3
                             ? top.num("rho_air_kg_m3", in(0.5, 2.0))
                             : top.num_or("rho_air_kg_m3", in(0.5, 2.0), 1.226);
    top.finish();

    const double big = 1e20;
    const TableReader hull = f.need_table("plant.hull");
    if (d.kind == VesselKind::Tanker3) {
        TankerParams &p = d.tanker;
        p.rho_water_kg_m3 = rho_w;
        p.rho_air_kg_m3 = rho_a;
        p.length_m = vf.length_m;
        p.beam_m = vf.beam_m;
        p.draft_m = vf.draft_m;
        if (!(p.beam_m > 0.0) || !(p.draft_m > 0.0)) {
            throw Error(d.source + ": vessel: beam_m and draft_m are required for the tanker");
        }
        p.mass_kg = hull.num("mass_kg", in(1.0, big));
        p.xg_m = hull.num("xg_m", in(-0.5 * p.length_m, 0.5 * p.length_m));
        p.iz_kg_m2 = hull.num("iz_kg_m2", in(1.0, big));
        p.x_udot = hull.num("x_udot", in(-big, 0.0));
        p.y_vdot = hull.num("y_vdot", in(-big, 0.0));
        p.y_rdot = hull.num("y_rdot", in(-big, big));
        p.n_rdot = hull.num("n_rdot", in(-big, 0.0));
        p.x_u = hull.num("x_u", in(-big, 0.0));
        p.y_v = hull.num("y_v", in(-big, 0.0));
        p.y_r = hull.num("y_r", in(-big, big));
        p.n_v = hull.num("n_v", in(-big, big));
        p.n_r = hull.num("n_r", in(-big, 0.0));
        hull.finish();
        const TableReader cur = f.need_table("plant.current");
        p.current = read_coeffs(cur, cur.where("cx/cy/cn"));
        p.cy_crossflow = cur.num("cy_crossflow", in(0.0, 5.0));
        cur.finish();
        const TableReader wind = f.need_table("plant.wind");
        p.wind = read_coeffs(wind, wind.where("cx/cy/cn"));
        p.wind_af_m2 = wind.num("af_m2", in(0.0, 1e6));
        p.wind_as_m2 = wind.num("as_m2", in(0.0, 1e6));
        wind.finish();
    } else {
        RovParams &p = d.rov;
        p.rho_water_kg_m3 = rho_w;
        p.mass_kg = hull.num("mass_kg", in(1e-3, big));
        p.iz_kg_m2 = hull.num("iz_kg_m2", in(1e-6, big));
        p.x_udot = hull.num("x_udot", in(-big, 0.0));
        p.y_vdot = hull.num("y_vdot", in(-big, 0.0));
        p.z_wdot = hull.num("z_wdot", in(-big, 0.0));
        p.n_rdot = hull.num("n_rdot", in(-big, 0.0));
        p.x_u = hull.num("x_u", in(-big, 0.0));
        p.y_v = hull.num("y_v", in(-big, 0.0));
        p.z_w = hull.num("z_w", in(-big, 0.0));
        p.n_r = hull.num("n_r", in(-big, 0.0));
        p.x_uu = hull.num("x_uu", in(-big, 0.0));
        p.y_vv = hull.num("y_vv", in(-big, 0.0));
        p.z_ww = hull.num("z_ww", in(-big, 0.0));
        p.n_rr = hull.num("n_rr", in(-big, 0.0));
        p.net_buoyancy_N = hull.num("net_buoyancy_N", in(-1e9, 1e9));
        hull.finish();
        // the ROV model has no current/wind coefficient tables
        for (const char *t : {"plant.current", "plant.wind"}) {
            const TableReader extra = f.table(t);
            if (extra.present()) {
                extra.fail(nullptr, "not used by model \"rov4\" (remove the table)");
            }
        }
    }

    const TableReader drift = f.table("plant.drift");
    if (drift.present()) {
        DriftParams &q = d.drift;
        q.omega_rad_s = drift.vec("omega_rad_s", 2, kAnyLen, in(0.0, 100.0));
        check_increasing(q.omega_rad_s, drift.where("omega_rad_s"));
        q.dx_N_m2 = drift.vec("dx_N_m2", 2, kAnyLen, in(-big, big));
        q.dy_N_m2 = drift.vec("dy_N_m2", 2, kAnyLen, in(-big, big));
        q.dn_Nm_m2 = drift.vec("dn_Nm_m2", 2, kAnyLen, in(-big, big));
        same_len({&q.dx_N_m2, &q.dy_N_m2, &q.dn_Nm_m2}, q.omega_rad_s.size(),
                 drift.where("dx/dy/dn"));
        std::vector<double> h = drift.vec("heading_deg", 2, kAnyLen, in(0.0, 180.0));
        check_increasing(h, drift.where("heading_deg"));
        if (h.front() != 0.0 || h.back() != 180.0) {
            drift.fail("heading_deg", "must run from 0 to 180");
        }
        for (double &x : h) {
            x *= kDeg;
        }
        q.psi_rad = h;
        q.hx = drift.vec("hx", 2, kAnyLen, in(-10.0, 10.0));
        q.hy = drift.vec("hy", 2, kAnyLen, in(-10.0, 10.0));
        q.hn = drift.vec("hn", 2, kAnyLen, in(-10.0, 10.0));
        same_len({&q.hx, &q.hy, &q.hn}, h.size(), drift.where("hx/hy/hn"));
        q.qtf_length_m = drift.num("qtf_length_m", in(0.0, 1e4));
        q.qtf_lag_s = drift.num("qtf_lag_s", in(-1e3, 1e3));
        drift.finish();
    }

    const TableReader rao = f.table("plant.rao");
    d.rao.length_m = rao.num_or("length_m", in(0.0, 1e4), vf.length_m);
    d.rao.beam_m = rao.num_or("beam_m", in(0.0, 1e4), vf.beam_m);
    d.rao.draft_m = rao.num_or("draft_m", in(0.0, 1e4), vf.draft_m);
    d.rao.yaw_gain = rao.num_or("yaw_gain", in(0.0, 100.0), 0.0);
    rao.finish();

    const TableReader sen = f.need_table("plant.sensors");
    SensorParams &s = d.sensors;
    const std::vector<double> ant = sen.vec("antenna_m", 3, 3, in(-1e4, 1e4));
    for (std::size_t i = 0; i < 3; ++i) {
        s.antenna_m[i] = ant[i];
    }
    s.pos_rate_hz = sen.num("pos_rate_hz", in(1e-3, 1e3));
    s.heading_rate_hz = sen.num("heading_rate_hz", in(1e-3, 1e3));
    s.pos_sigma_m = sen.num("pos_sigma_m", in(0.0, 1e3));
    s.pos_gm_sigma_m = sen.num("pos_gm_sigma_m", in(0.0, 1e3));
    s.pos_gm_tau_s = sen.num("pos_gm_tau_s", in(1e-3, 1e6));
    s.pos_dropout_rate_hz = sen.num("pos_dropout_rate_hz", in(0.0, 10.0));
    s.pos_dropout_mean_s = sen.num("pos_dropout_mean_s", in(0.0, 1e5));
    s.heading_sigma_rad = sen.num("heading_sigma_deg", in(0.0, 90.0)) * kDeg;
    s.yaw_rate_sigma_rad_s = sen.num("yaw_rate_sigma_deg_s", in(0.0, 90.0)) * kDeg;
    s.vel_sigma_m_s = sen.num("vel_sigma_m_s", in(0.0, 100.0));
    s.depth_sigma_m = sen.num_or("depth_sigma_m", in(0.0, 100.0), 0.0);
    s.wind_sigma_m_s = sen.num_or("wind_sigma_m_s", in(0.0, 100.0), 0.0);
    s.has_vel = sen.flag_or("has_vel", true);
    s.has_depth = sen.flag_or("has_depth", d.kind == VesselKind::Rov4);
    s.has_wind = sen.flag_or("has_wind", d.kind == VesselKind::Tanker3);
    sen.finish();

    validate(d);
    return d;
}

} // namespace hfplant
