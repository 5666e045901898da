// Two readers, one file: the firmware's vessel loader (hf_vessel_load, firmware/port) and the
// plant simulator's own reader (hfplant::load_vessel_file, plant_sim/config) must agree on every
// quantity they both read from config/vessels/*.toml, in SI. The C builders of
// tests/support/hf_test_vessels.h (for tests that cannot read files) must agree with the loaded
// files too. The plant may not link the firmware (plant_sim/CMakeLists.txt); this test may.
//
// usage: test_agreement [--self-test] [--root DIR]
//   (default)    compare; print the values and every difference; exit 1 on any difference
//   --self-test  perturb each compared quantity in turn (relative 1e-6) and check that the
//                comparison then reports exactly one new or changed difference: no comparison
//                is dead (also when the files and builders already differ somewhere)
//   --root DIR   read DIR/config/vessels/*.toml instead of the source tree's
#include "hfplant/vessel_file.hpp"

#include "hf_test_vessels.h"
#include "hf_vessel_load.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace
{

std::string g_root = HF_SOURCE_DIR;

// hf_real_t is double in the host build the plant is built with; a float core would round.
constexpr double kRelTol = sizeof(hf_real_t) == sizeof(double) ? 1e-12 : 2e-7;

/// Collects pairs of values under a label; one of them may be perturbed (self-test).
class Compare
{
  public:
    Compare(std::string section, long perturb) : section_(std::move(section)), perturb_(perturb) {}

    void num(const std::string &label, double a, double b)
    {
        if (count_++ == perturb_) {
            b = b * (1.0 + 1e-6) + 1e-6;
        }
        const double scale = std::max({1.0, std::fabs(a), std::fabs(b)});
        if (!(std::fabs(a - b) <= kRelTol * scale)) {
            diffs_.push_back(label + ": " + fmt(a) + " vs " + fmt(b));
        }
    }

    void text(const std::string &label, const std::string &a, std::string b)
    {
        if (count_++ == perturb_) {
            b += "~";
        }
        if (a != b) {
            diffs_.push_back(label + ": \"" + a + "\" vs \"" + b + "\"");
        }
    }

    long count() const
    {
        return count_;
    }
    const std::vector<std::string> &diffs() const
    {
        return diffs_;
    }
    const std::string &section() const
    {
        return section_;
    }

  private:
    static std::string fmt(double v)
    {
        char b[40];
        (void)std::snprintf(b, sizeof b, "%.17g", v);
        return b;
    }
    std::string section_;
    long perturb_;
    long count_ = 0;
    std::vector<std::string> diffs_;
};

// hf_vessel_load(path, out, err, len), or the older form with a hf_vessel_extra_t * before err
// (passed NULL): whichever the firmware has. Returns its status, 0 = success.
template <class F>
auto fw_load(F f, const char *path, hf_vessel_t *v, char *err, std::size_t n)
    -> decltype(static_cast<int>(f(path, v, err, n)))
{
    return static_cast<int>(f(path, v, err, n));
}
template <class F>
auto fw_load(F f, const char *path, hf_vessel_t *v, char *err, std::size_t n)
    -> decltype(static_cast<int>(f(path, v, nullptr, err, n)))
{
    return static_cast<int>(f(path, v, nullptr, err, n));
}

const char *plant_type(hfplant::ThrusterType t)
{
    return hfplant::thruster_type_name(t);
}

std::string thr_label(std::size_t i, const char *q)
{
    return "thruster[" + std::to_string(i) + "]." + q;
}

/// Firmware loader (a) against the plant's reader (b): every quantity both read.
void loader_vs_plant(Compare &c, const hf_vessel_t &a, const hfplant::VesselFile &b)
{
    // beam_m, draft_m, displacement_m3, block_coeff: read by the plant only
    c.text("vessel.name", a.name, b.name);
    c.num("vessel.length_m", a.length_m, b.length_m);
    c.text("vessel.allocation", hf_alloc_method_str(a.alloc_method), b.allocation);
    for (std::size_t k = 0; k < 2; ++k) {
        c.num("vessel.control_point_m[" + std::to_string(k) + "]", a.control_point_m[k],
              b.control_point_m[k]);
    }
    for (std::size_t k = 0; k < 3; ++k) {
        c.num("vessel.mass_diag[" + std::to_string(k) + "]", a.mass_diag[k], b.mass_diag[k]);
        c.num("vessel.damp_lin[" + std::to_string(k) + "]", a.damp_lin[k], b.damp_lin[k]);
    }
    c.num("depth.enabled", a.depth.enabled ? 1.0 : 0.0, b.depth_enabled ? 1.0 : 0.0);
    c.num("thruster count", a.n_thrusters, static_cast<double>(b.thrusters.size()));
    const std::size_t n = std::min<std::size_t>(a.n_thrusters, b.thrusters.size());
    for (std::size_t i = 0; i < n; ++i) {
        const hf_thruster_cfg_t &t = a.thr[i];
        const hfplant::ThrusterConfig &p = b.thrusters[i];
        c.num(thr_label(i, "id"), t.id, p.id);
        c.text(thr_label(i, "name"), t.name, p.name);
        c.text(thr_label(i, "type"), hf_thruster_type_str(t.type), plant_type(p.type));
        c.num(thr_label(i, "x_m"), t.x_m, p.x_m);
        c.num(thr_label(i, "y_m"), t.y_m, p.y_m);
        c.num(thr_label(i, "z_m"), t.z_m, p.z_m);
        c.num(thr_label(i, "direction_rad"), t.direction_rad, p.direction_rad);
        c.num(thr_label(i, "max_fwd_N"), t.max_fwd_N, p.max_fwd_N);
        c.num(thr_label(i, "max_rev_N"), t.max_rev_N, p.max_rev_N);
        c.num(thr_label(i, "k_thrust_N_s2"), t.k_thrust_N_s2, p.k_thrust_N_s2);
        c.num(thr_label(i, "angle_min_rad"), t.angle_min_rad, p.angle_min_rad);
        c.num(thr_label(i, "angle_max_rad"), t.angle_max_rad, p.angle_max_rad);
        c.num(thr_label(i, "angle_rate_rad_s"), t.angle_rate_rad_s, p.angle_rate_rad_s);
        c.num(thr_label(i, "speed_rate_rps_s"), t.speed_rate_rps_s, p.speed_rate_rps_s);
        c.num(thr_label(i, "time_const_s"), t.time_const_s, p.time_const_s);
        c.num(thr_label(i, "power_group"), t.power_group, p.power_group);
    }
}

/// C builder (a) against the firmware loader (b): every number of hf_vessel_t (names: the
/// builders carry none).
void builder_vs_loader(Compare &c, const hf_vessel_t &a, const hf_vessel_t &b)
{
    c.num("n_thrusters", a.n_thrusters, b.n_thrusters);
    c.text("alloc_method", hf_alloc_method_str(a.alloc_method),
           hf_alloc_method_str(b.alloc_method));
    c.num("length_m", a.length_m, b.length_m);
    for (std::size_t k = 0; k < 2; ++k) {
        c.num("control_point_m[" + std::to_string(k) + "]", a.control_point_m[k],
              b.control_point_m[k]);
    }
    for (std::size_t k = 0; k < 3; ++k) {
        const std::string s = "[" + std::to_string(k) + "]";
        c.num("mass_diag" + s, a.mass_diag[k], b.mass_diag[k]);
        c.num("damp_lin" + s, a.damp_lin[k], b.damp_lin[k]);
        c.num("max_speed" + s, a.max_speed[k], b.max_speed[k]);
        c.num("max_accel" + s, a.max_accel[k], b.max_accel[k]);
        c.num("gains.kp" + s, a.gains.kp[k], b.gains.kp[k]);
        c.num("gains.kd" + s, a.gains.kd[k], b.gains.kd[k]);
        c.num("gains.ki" + s, a.gains.ki[k], b.gains.ki[k]);
        c.num("meas_std" + s, a.meas_std[k], b.meas_std[k]);
        c.num("wave_std" + s, a.wave_std[k], b.wave_std[k]);
    }
    c.num("gains.ti_s", a.gains.ti_s, b.gains.ti_s);
    c.num("bias_feedforward", a.bias_feedforward ? 1.0 : 0.0, b.bias_feedforward ? 1.0 : 0.0);
    c.num("wave_peak_period_s", a.wave_peak_period_s, b.wave_peak_period_s);
    c.num("wave_damping", a.wave_damping, b.wave_damping);
    c.num("depth.enabled", a.depth.enabled ? 1.0 : 0.0, b.depth.enabled ? 1.0 : 0.0);
    c.num("depth.kp_N_m", a.depth.kp_N_m, b.depth.kp_N_m);
    c.num("depth.kd_N_s_m", a.depth.kd_N_s_m, b.depth.kd_N_s_m);
    c.num("depth.ki_N_m_s", a.depth.ki_N_m_s, b.depth.ki_N_m_s);
    c.num("depth.mass_kg", a.depth.mass_kg, b.depth.mass_kg);
    c.num("depth.damp_N_s_m", a.depth.damp_N_s_m, b.depth.damp_N_s_m);
    c.num("depth.max_speed_m_s", a.depth.max_speed_m_s, b.depth.max_speed_m_s);
    const std::size_t n = std::min<std::size_t>(a.n_thrusters, b.n_thrusters);
    for (std::size_t i = 0; i < n; ++i) {
        const hf_thruster_cfg_t &t = a.thr[i];
        const hf_thruster_cfg_t &u = b.thr[i];
        c.num(thr_label(i, "id"), t.id, u.id);
        c.text(thr_label(i, "type"), hf_thruster_type_str(t.type), hf_thruster_type_str(u.type));
        c.num(thr_label(i, "x_m"), t.x_m, u.x_m);
        c.num(thr_label(i, "y_m"), t.y_m, u.y_m);
        c.num(thr_label(i, "z_m"), t.z_m, u.z_m);
        c.num(thr_label(i, "direction_rad"), t.direction_rad, u.direction_rad);
        c.num(thr_label(i, "max_fwd_N"), t.max_fwd_N, u.max_fwd_N);
        c.num(thr_label(i, "max_rev_N"), t.max_rev_N, u.max_rev_N);
        c.num(thr_label(i, "k_thrust_N_s2"), t.k_thrust_N_s2, u.k_thrust_N_s2);
        c.num(thr_label(i, "angle_min_rad"), t.angle_min_rad, u.angle_min_rad);
        c.num(thr_label(i, "angle_max_rad"), t.angle_max_rad, u.angle_max_rad);
        c.num(thr_label(i, "angle_rate_rad_s"), t.angle_rate_rad_s, u.angle_rate_rad_s);
        c.num(thr_label(i, "speed_rate_rps_s"), t.speed_rate_rps_s, u.speed_rate_rps_s);
        c.num(thr_label(i, "time_const_s"), t.time_const_s, u.time_const_s);
        c.num(thr_label(i, "power_group"), t.power_group, u.power_group);
    }
}

struct Loaded {
    std::string file;
    hf_vessel_t fw{};
    hfplant::VesselFile plant;
    hf_vessel_t builder{};
};

bool load(const char *rel, hf_vessel_t (*builder)(), Loaded &out)
{
    out.file = g_root + "/" + rel;
    char err[512] = {0};
    if (fw_load(hf_vessel_load, out.file.c_str(), &out.fw, err, sizeof err) != 0) {
        std::printf("FAIL firmware loader: %s\n", err);
        return false;
    }
    try {
        out.plant = hfplant::load_vessel_file(out.file);
    } catch (const hfplant::Error &e) {
        std::printf("FAIL plant reader: %s\n", e.what());
        return false;
    }
    out.builder = builder();
    return true;
}

void print_values(const char *rel, const hfplant::VesselFile &v)
{
    std::printf("%s (%s, L %.6g m, %zu thrusters), SI as both readers give them:\n", rel,
                v.name.c_str(), v.length_m, v.thrusters.size());
    std::printf("  %-3s %-12s %9s %8s %6s %9s %9s %9s %9s %9s %9s %9s %7s %3s\n", "id", "type",
                "x_m", "y_m", "z_m", "dir_rad", "fwd_N", "rev_N", "k_N_s2", "amin_rad", "amax_rad",
                "rate_r/s", "n'_r/s2", "grp");
    for (const hfplant::ThrusterConfig &t : v.thrusters) {
        std::printf("  %-3d %-12s %9.4g %8.4g %6.3g %9.6f %9.4g %9.4g %9.4g %9.6f %9.6f %9.6f "
                    "%7.4g %3d  tau %.3g s\n",
                    t.id, hfplant::thruster_type_name(t.type), t.x_m, t.y_m, t.z_m, t.direction_rad,
                    t.max_fwd_N, t.max_rev_N, t.k_thrust_N_s2, t.angle_min_rad, t.angle_max_rad,
                    t.angle_rate_rad_s, t.speed_rate_rps_s, t.power_group, t.time_const_s);
    }
}

// All comparisons of one vessel with quantity `perturb` changed (-1: none).
std::vector<Compare> compare_all(const Loaded &l, const char *rel, long perturb_loader,
                                 long perturb_builder)
{
    std::vector<Compare> out;
    out.emplace_back(std::string(rel) + ": firmware loader vs plant reader", perturb_loader);
    loader_vs_plant(out.back(), l.fw, l.plant);
    out.emplace_back(std::string(rel) + ": C builder (hf_test_vessels.h) vs firmware loader",
                     perturb_builder);
    builder_vs_loader(out.back(), l.builder, l.fw);
    return out;
}

} // namespace

int main(int argc, char **argv)
{
    bool self_test = false;
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--self-test") == 0) {
            self_test = true;
        } else if (std::strcmp(argv[i], "--root") == 0 && i + 1 < argc) {
            g_root = argv[++i];
        } else {
            std::printf("usage: test_agreement [--self-test] [--root DIR]\n");
            return 2;
        }
    }
    struct Ship {
        const char *rel;
        hf_vessel_t (*builder)();
    };
    const Ship ships[] = {{"config/vessels/shuttle_tanker.toml", hf_test_tanker},
                          {"config/vessels/rov_ukwial.toml", hf_test_rov}};
    int failures = 0;
    for (const Ship &s : ships) {
        Loaded l;
        if (!load(s.rel, s.builder, l)) {
            ++failures;
            continue;
        }
        std::vector<Compare> base = compare_all(l, s.rel, -1, -1);
        if (!self_test) {
            print_values(s.rel, l.plant);
            for (const Compare &c : base) {
                std::printf("  %s: %ld quantities, %zu differ\n", c.section().c_str(), c.count(),
                            c.diffs().size());
                for (const std::string &d : c.diffs()) {
                    std::printf("    DIFFERS %s\n", d.c_str());
                }
                failures += static_cast<int>(c.diffs().size());
            }
            continue;
        }
        // Self-test: every single perturbation must be reported, and only it.
        for (std::size_t sec = 0; sec < base.size(); ++sec) {
            long detected = 0;
            const long n = base[sec].count();
            for (long k = 0; k < n; ++k) {
                const std::vector<Compare> p =
                    compare_all(l, s.rel, sec == 0 ? k : -1, sec == 1 ? k : -1);
                // differences that are new or changed by the perturbation
                std::size_t extra = 0;
                for (const std::string &d : p[sec].diffs()) {
                    const auto &b = base[sec].diffs();
                    extra += std::find(b.begin(), b.end(), d) == b.end() ? 1U : 0U;
                }
                if (extra == 1) {
                    ++detected;
                } else {
                    std::printf("FAIL %s: perturbing quantity %ld gave %zu new differences\n",
                                base[sec].section().c_str(), k, extra);
                    ++failures;
                }
            }
            std::printf("%s: %ld of %ld perturbed quantities (relative 1e-6) detected\n",
                        base[sec].section().c_str(), detected, n);
        }
    }
    std::printf("%s: %s\n", self_test ? "self-test" : "agreement", failures == 0 ? "ok" : "FAILED");
    return failures == 0 ? 0 : 1;
}
