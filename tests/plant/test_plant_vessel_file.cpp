// The plant's own vessel-file reader (hfplant::load_vessel_file, plant_sim/config): the shipped
// files load, and every class of bad file is refused with "file:line: field: problem", the same
// classes as the controller's loader refuses (tests/port/test_vessel_load.c) plus the TOML the
// plant's parser (toml++) reads but the format does not allow. Bad files are one textual edit
// of a small valid vessel (kBase).
#include "hfplant/angles.hpp"
#include "hfplant/toml_reader.hpp"
#include "hfplant/vessel_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>

using namespace hfplant;

namespace
{

const std::string kRoot = HF_SOURCE_DIR;

// A valid two-thruster vessel; line numbers are quoted by the cases below.
const std::string kBase = "[vessel]\n"                             // 1
                          "name = \"mini\"\n"                      // 2
                          "length_m = 10.0\n"                      // 3
                          "allocation = \"minpower\"\n"            // 4
                          "control_point_m = [0.0, 0.0]\n"         // 5
                          "mass_diag = [1000.0, 1500.0, 8000.0]\n" // 6
                          "damp_lin = [100.0, 200.0, 500.0]\n"     // 7
                          "[control]\n"                            // 8
                          "kp = [1.0, 1.0, 1.0]\n"                 // 9
                          "kd = [2.0, 2.0, 2.0]\n"                 // 10
                          "ki = [0.1, 0.1, 0.1]\n"                 // 11
                          "ti_s = 10.0\n"                          // 12
                          "[guidance]\n"                           // 13
                          "max_speed_m_s = [1.0, 0.5]\n"           // 14
                          "max_yaw_rate_deg_s = 5.0\n"             // 15
                          "max_accel_m_s2 = [0.1, 0.05]\n"         // 16
                          "max_yaw_accel_deg_s2 = 1.0\n"           // 17
                          "[estimator]\n"                          // 18
                          "wave_peak_period_s = 8.0\n"             // 19
                          "wave_damping = 0.1\n"                   // 20
                          "[[thruster]]\n"                         // 21
                          "id = 1\n"                               // 22
                          "name = \"bow tunnel\"\n"                // 23
                          "type = \"tunnel\"\n"                    // 24
                          "position_m = [4.0, 0.0, 1.0]\n"         // 25
                          "direction_deg = 90.0\n"                 // 26
                          "max_thrust_fwd_N = 1000.0\n"            // 27
                          "max_thrust_rev_N = 800.0\n"             // 28
                          "thrust_coeff_N_s2 = 2.0\n"              // 29
                          "speed_rate_rpm_s = 10.0\n"              // 30
                          "time_const_s = 1.0\n"                   // 31
                          "power_group = 1\n"                      // 32
                          "[[thruster]]\n"                         // 33
                          "id = 2\n"                               // 34
                          "name = \"stern azimuth\"\n"             // 35
                          "type = \"azimuth\"\n"                   // 36
                          "position_m = [-4.0, 0.0, 1.0]\n"        // 37
                          "max_thrust_fwd_N = 2000.0\n"            // 38
                          "max_thrust_rev_N = 0.0\n"               // 39
                          "thrust_coeff_N_s2 = 3.0\n"              // 40
                          "angle_min_deg = -180.0\n"               // 41
                          "angle_max_deg = 180.0\n"                // 42
                          "angle_rate_deg_s = 10.0\n"              // 43
                          "speed_rate_rpm_s = 10.0\n"              // 44
                          "time_const_s = 2.0\n"                   // 45
                          "power_group = 2\n";                     // 46

class TempFile
{
  public:
    explicit TempFile(const std::string &text)
    {
        char tmpl[] = "/tmp/hfplant_vessel_XXXXXX";
        const int fd = mkstemp(tmpl);
        path_ = tmpl;
        std::ofstream(path_, std::ios::binary) << text;
        if (fd >= 0) {
            close(fd);
        }
    }
    ~TempFile()
    {
        std::remove(path_.c_str());
    }
    TempFile(const TempFile &) = delete;
    TempFile &operator=(const TempFile &) = delete;
    const std::string &path() const
    {
        return path_;
    }

  private:
    std::string path_;
};

// kBase with `from` (must occur exactly once) replaced by `to`.
std::string edit(const std::string &base, const std::string &from, const std::string &to)
{
    const std::size_t at = base.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    EXPECT_EQ(base.find(from, at + 1), std::string::npos) << "not unique: " << from;
    std::string s = base;
    if (at != std::string::npos) {
        s.replace(at, from.size(), to);
    }
    return s;
}

struct Bad {
    const char *what;
    std::string text;
    unsigned line; // 0: the message has no line
    const char *msg;
};

void expect_refused(const Bad &c)
{
    TempFile f(c.text);
    try {
        (void)load_vessel_file(f.path());
        ADD_FAILURE() << c.what << ": accepted";
    } catch (const Error &e) {
        const std::string err = e.what();
        const std::string head =
            f.path() + (c.line > 0 ? ":" + std::to_string(c.line) + ": " : std::string(": "));
        EXPECT_EQ(err.rfind(head, 0), 0u) << c.what << ": want '" << head << "...', got: " << err;
        EXPECT_NE(err.find(c.msg), std::string::npos)
            << c.what << ": want '" << c.msg << "' in: " << err;
    }
}

} // namespace

TEST(plant_vessel_file, test_vessel_file__base_text_loads_in_si)
{
    TempFile f(kBase);
    const VesselFile v = load_vessel_file(f.path());
    EXPECT_EQ(v.name, "mini");
    EXPECT_EQ(v.allocation, "minpower");
    ASSERT_EQ(v.thrusters.size(), 2u);
    const ThrusterConfig &t = v.thrusters[0], &a = v.thrusters[1];
    EXPECT_EQ(t.type, ThrusterType::Tunnel);
    EXPECT_DOUBLE_EQ(t.direction_rad, kPi / 2.0);
    EXPECT_DOUBLE_EQ(t.speed_rate_rps_s, 10.0 / 60.0);
    EXPECT_DOUBLE_EQ(t.angle_rate_rad_s, 0.0);
    EXPECT_DOUBLE_EQ(t.z_m, 1.0);
    EXPECT_EQ(a.type, ThrusterType::Azimuth);
    EXPECT_DOUBLE_EQ(a.direction_rad, 0.0); // optional for an azimuth
    EXPECT_DOUBLE_EQ(a.angle_min_rad, -kPi);
    EXPECT_DOUBLE_EQ(a.angle_max_rad, kPi);
    EXPECT_DOUBLE_EQ(a.angle_rate_rad_s, 10.0 * kPi / 180.0);
    EXPECT_EQ(a.power_group, 2);
    EXPECT_FALSE(v.depth_enabled);
    EXPECT_DOUBLE_EQ(v.beam_m, 0.0); // not in the file
}

TEST(plant_vessel_file, test_vessel_file__shipped_files_load)
{
    const VesselFile t = load_vessel_file(kRoot + "/config/vessels/shuttle_tanker.toml");
    EXPECT_EQ(t.thrusters.size(), 6u);
    EXPECT_DOUBLE_EQ(t.control_point_m[0], 120.0);
    EXPECT_DOUBLE_EQ(t.beam_m, 48.7);
    const VesselFile r = load_vessel_file(kRoot + "/config/vessels/rov_ukwial.toml");
    EXPECT_EQ(r.thrusters.size(), 6u);
    EXPECT_TRUE(r.depth_enabled);
    EXPECT_EQ(horizontal_rank(r.thrusters), 3);
}

TEST(plant_vessel_file, test_vessel_file__missing_fields_are_named)
{
    expect_refused({"missing", edit(kBase, "max_thrust_fwd_N = 2000.0\n", ""), 33,
                    "thruster[1]: missing key 'max_thrust_fwd_N'"});
    expect_refused({"missing_table",
                    edit(kBase, "[estimator]\nwave_peak_period_s = 8.0\nwave_damping = 0.1\n", ""),
                    0, "estimator: missing table [estimator]"});
    expect_refused({"missing_dir", edit(kBase, "direction_deg = 90.0\n", ""), 21,
                    "thruster[0]: missing key 'direction_deg'"});
    expect_refused({"no_thrusters", kBase.substr(0, kBase.find("[[thruster]]")), 0,
                    "thruster: no [[thruster]] entries"});
}

TEST(plant_vessel_file, test_vessel_file__nan_and_inf_are_refused)
{
    expect_refused({"nan", edit(kBase, "max_thrust_fwd_N = 2000.0", "max_thrust_fwd_N = nan"), 38,
                    "thruster[1].max_thrust_fwd_N: must be finite (got nan)"});
    expect_refused({"inf", edit(kBase, "[1000.0, 1500.0, 8000.0]", "[1000.0, -inf, 8000.0]"), 6,
                    "vessel.mass_diag: element 1 must be finite (got -inf)"});
    expect_refused({"inf_pos", edit(kBase, "[-4.0, 0.0, 1.0]", "[-4.0, 0.0, inf]"), 37,
                    "thruster[1].position_m: element 2 must be finite (got inf)"});
    expect_refused({"nan_ctrl", edit(kBase, "ti_s = 10.0", "ti_s = nan"), 12,
                    "control.ti_s: must be finite (got nan)"});
}

TEST(plant_vessel_file, test_vessel_file__out_of_range_values_are_refused)
{
    expect_refused({"neg_rev", edit(kBase, "max_thrust_rev_N = 800.0", "max_thrust_rev_N = -800.0"),
                    28, "thruster[0].max_thrust_rev_N: must be >= 0 (got -800)"});
    expect_refused({"zero_fwd", edit(kBase, "max_thrust_fwd_N = 1000.0", "max_thrust_fwd_N = 0"),
                    27, "thruster[0].max_thrust_fwd_N: must be > 0 (got 0)"});
    expect_refused({"k", edit(kBase, "thrust_coeff_N_s2 = 3.0", "thrust_coeff_N_s2 = 0.0"), 40,
                    "thruster[1].thrust_coeff_N_s2: must be > 0 (got 0)"});
    expect_refused({"mass", edit(kBase, "[1000.0, 1500.0, 8000.0]", "[1000.0, 1500.0, -1.0]"), 6,
                    "vessel.mass_diag: element 2: must be > 0 (got -1)"});
    expect_refused(
        {"ti", edit(kBase, "ti_s = 10.0", "ti_s = 0.0"), 12, "control.ti_s: must be > 0 (got 0)"});
    expect_refused({"zeta", edit(kBase, "wave_damping = 0.1", "wave_damping = 1.5"), 20,
                    "estimator.wave_damping: 1.5 out of range [0, 1]"});
    expect_refused({"srate",
                    edit(kBase, "speed_rate_rpm_s = 10.0\ntime_const_s = 1.0",
                         "speed_rate_rpm_s = -1.0\ntime_const_s = 1.0"),
                    30, "thruster[0].speed_rate_rpm_s: must be > 0 (got -1)"});
    expect_refused({"tau", edit(kBase, "time_const_s = 2.0", "time_const_s = -2.0"), 45,
                    "thruster[1].time_const_s: must be >= 0 (got -2)"});
    expect_refused({"neg_id", edit(kBase, "id = 1\n", "id = -1\n"), 22,
                    "thruster[0].id: must be in 0..2147483647 (got -1)"});
    expect_refused({"big_group", edit(kBase, "power_group = 2\n", "power_group = 4294967296\n"), 46,
                    "thruster[1].power_group: must be in 0..2147483647"});
    expect_refused({"beam", edit(kBase, "length_m = 10.0\n", "length_m = 10.0\nbeam_m = -4.0\n"), 4,
                    "vessel.beam_m: must be > 0 (got -4)"});
    expect_refused({"cb", edit(kBase, "length_m = 10.0\n", "length_m = 10.0\nblock_coeff = 1.2\n"),
                    4, "vessel.block_coeff: 1.2 out of range (0, 1]"});
}

TEST(plant_vessel_file, test_vessel_file__angles_types_ids_and_layout_are_checked)
{
    std::string t = edit(kBase, "angle_min_deg = -180.0", "angle_min_deg = 90.0");
    t = edit(t, "angle_max_deg = 180.0", "angle_max_deg = 45.0");
    expect_refused(
        {"angles", t, 42, "thruster[1].angle_max_deg: angle_min_deg (90) > angle_max_deg (45)"});
    expect_refused({"sector", edit(kBase, "angle_max_deg = 180.0", "angle_max_deg = 200.0"), 42,
                    "sector [-180, 200] deg must lie in [-360, 360] and span <= 360 deg"});
    expect_refused({"rudder", edit(kBase, "type = \"azimuth\"", "type = \"main_rudder\""), 42,
                    "rudder limits [-180, 180] deg must contain 0 and lie within (-90, 90)"});
    expect_refused({"rate", edit(kBase, "angle_rate_deg_s = 10.0", "angle_rate_deg_s = 0.0"), 43,
                    "thruster[1].angle_rate_deg_s: must be > 0 (got 0)"});
    expect_refused({"type", edit(kBase, "type = \"azimuth\"", "type = \"azimut\""), 36,
                    "thruster[1].type: unknown thruster type \"azimut\""});
    expect_refused({"method", edit(kBase, "\"minpower\"", "\"min-power\""), 4,
                    "vessel.allocation: unknown method \"min-power\""});
    expect_refused({"dup", edit(kBase, "id = 2\n", "id = 1\n"), 34,
                    "thruster[1].id: duplicate id 1 (also thruster[0], line 22)"});
    expect_refused({"not_apply",
                    edit(kBase, "type = \"tunnel\"\n", "type = \"tunnel\"\nangle_min_deg = 0.0\n"),
                    25,
                    "thruster[0].angle_min_deg: does not apply to a thruster of type \"tunnel\""});
    std::string v = edit(kBase, "type = \"tunnel\"", "type = \"vertical\"");
    expect_refused({"vertical_dir", v, 26, "thruster[0].direction_deg: does not apply"});
    // Bow tunnel turned to push forward: X from both, Y and N only through the azimuth's fy.
    expect_refused({"rank", edit(kBase, "direction_deg = 90.0", "direction_deg = 0.0"), 0,
                    "thruster: the horizontal thrusters cannot control surge, sway and yaw (rank "
                    "of T over all 3 columns is 2 < 3)"});
    expect_refused({"depth",
                    kBase +
                        "[depth]\nenabled = true\nkp_N_m = 1.0\nkd_N_s_m = 1.0\nki_N_m_s = 0.0\n"
                        "mass_kg = 1.0\ndamp_N_s_m = 1.0\nmax_speed_m_s = 1.0\n",
                    48, "depth.enabled: true needs at least one thruster of type \"vertical\""});
    expect_refused(
        {"depth_missing", kBase + "[depth]\nenabled = true\n", 47, "depth: missing key 'kp_N_m'"});
    std::string many = kBase;
    for (int i = 3; i <= static_cast<int>(kMaxThrusters) + 1; ++i) {
        many += "[[thruster]]\nid = " + std::to_string(i) + "\nname = \"t" + std::to_string(i) +
                "\"\ntype = \"tunnel\"\nposition_m = [0.0, 0.0, 0.0]\ndirection_deg = 90.0\n"
                "max_thrust_fwd_N = 1.0\nmax_thrust_rev_N = 1.0\nthrust_coeff_N_s2 = 1.0\n"
                "speed_rate_rpm_s = 1.0\ntime_const_s = 1.0\npower_group = " +
                std::to_string(i) + "\n";
    }
    // thruster kMaxThrusters + 1 starts 46 + 12 (kMaxThrusters - 2) + 1 lines in
    expect_refused({"many", many, 46u + 12u * static_cast<unsigned>(kMaxThrusters - 2) + 1u,
                    "thruster[16]: too many thrusters: 17, at most 16"});
}

TEST(plant_vessel_file, test_vessel_file__unknown_keys_and_tables_are_refused)
{
    expect_refused({"key", edit(kBase, "ti_s = 10.0", "ti_sec = 10.0"), 12,
                    "control.ti_sec: unknown key (misspelt? see docs/vessel-file.md)"});
    expect_refused({"thr_key", edit(kBase, "power_group = 2\n", "power_group = 2\nnmae = \"x\"\n"),
                    47, "thruster[1].nmae: unknown key"});
    expect_refused({"table", kBase + "[vessle]\nx = 1\n", 47, "vessle: unknown table"});
    expect_refused({"top", "foo = 1\n" + kBase, 1, "foo: unknown key (keys belong in a [table])"});
    expect_refused(
        {"subtable", kBase + "[vessel.extra]\nx = 1\n", 47, "vessel.extra: unknown table"});
    expect_refused({"thr_subtable", kBase + "[thruster.extra]\nx = 1\n", 47,
                    "thruster[1].extra: unknown table"});
    expect_refused({"aot_vessel", edit(kBase, "[vessel]\n", "[[vessel]]\n"), 1,
                    "vessel: must be a [table], not an [[array of tables]]"});
    std::string t = edit(kBase, "[[thruster]]\nid = 1\n", "[thruster]\nid = 1\n");
    t = t.substr(0, t.find("[[thruster]]"));
    expect_refused({"thruster_table", t, 21, "thruster: must be an [[array of tables]]"});
    // of two problems, the one earliest in the file is reported
    expect_refused({"first", edit(kBase, "ti_s = 10.0", "ti_sec = 10.0") + "[vessle]\nx = 1\n", 12,
                    "control.ti_sec: unknown key"});
}

TEST(plant_vessel_file, test_vessel_file__wrong_types_and_toml_outside_the_format_are_refused)
{
    expect_refused({"str", edit(kBase, "length_m = 10.0", "length_m = \"10\""), 3,
                    "vessel.length_m: must be a number, not a string"});
    expect_refused({"bool", edit(kBase, "length_m = 10.0", "length_m = true"), 3,
                    "vessel.length_m: must be a number, not a boolean"});
    expect_refused({"date", edit(kBase, "length_m = 10.0", "length_m = 1979-05-27"), 3,
                    "vessel.length_m: must be a number, not a date"});
    expect_refused({"len", edit(kBase, "[0.0, 0.0]", "[0.0]"), 5,
                    "vessel.control_point_m: has 1 elements, expected 2"});
    expect_refused({"int", edit(kBase, "id = 1\n", "id = 1.0\n"), 22,
                    "thruster[0].id: must be an integer, not a float"});
    expect_refused({"longname", edit(kBase, "\"bow tunnel\"", "\"a thruster name far too long\""),
                    23, "thruster[0].name: must have 1..23 characters (got 28)"});
    expect_refused({"arr", edit(kBase, "kd = [2.0, 2.0, 2.0]", "kd = 2.0"), 10,
                    "control.kd: must be an array of numbers, not a float"});
    expect_refused({"arr_str", edit(kBase, "kd = [2.0, 2.0, 2.0]", "kd = [2.0, \"2\", 2.0]"), 10,
                    "control.kd: element 1 must be a number, not a string"});
    expect_refused({"nested", edit(kBase, "kd = [2.0, 2.0, 2.0]", "kd = [2.0, [2.0], 2.0]"), 10,
                    "control.kd: element 1 must be a number, not an array"});
    expect_refused({"bff", edit(kBase, "ti_s = 10.0\n", "ti_s = 10.0\nbias_feedforward = 1\n"), 13,
                    "control.bias_feedforward: must be true or false, not an integer"});
    expect_refused({"hex", edit(kBase, "id = 1\n", "id = 0x1\n"), 22,
                    "thruster[0].id: hexadecimal, octal and binary integers are not accepted"});
    expect_refused({"hex_num", edit(kBase, "length_m = 10.0", "length_m = 0o12"), 3,
                    "vessel.length_m: hexadecimal, octal and binary integers are not accepted"});
    expect_refused({"inline", edit(kBase, "[control]\n", "extra = {a = 1}\n[control]\n"), 8,
                    "vessel.extra: inline tables {...} are not accepted"});
    expect_refused(
        {"dotted", edit(kBase, "ti_s = 10.0", "ti.s = 10.0"), 12, "control.ti: unknown table"});
    expect_refused({"syntax", edit(kBase, "length_m = 10.0", "length_m = 10.0.0"), 3, ""});
    expect_refused({"syntax2", edit(kBase, "[guidance]", "[guidance"), 13, ""});
    expect_refused({"dup_key", edit(kBase, "ti_s = 10.0\n", "ti_s = 10.0\nti_s = 11.0\n"), 13, ""});
    expect_refused({"nul", edit(kBase, "name = \"mini\"", std::string("name = \"mi\0ni\"", 14)), 0,
                    "NUL byte"});
}

TEST(plant_vessel_file, test_vessel_file__unreadable_file_is_named)
{
    try {
        (void)load_vessel_file("/nonexistent/v.toml");
        ADD_FAILURE() << "accepted";
    } catch (const Error &e) {
        EXPECT_EQ(std::string(e.what()).rfind("/nonexistent/v.toml: cannot read", 0), 0u)
            << e.what();
    }
}

TEST(plant_vessel_file, test_wrap_pi__half_open_range_and_identity_inside)
{
    for (double a = -20.0; a <= 20.0; a += 0.01) {
        const double w = wrap_pi(a);
        EXPECT_GE(w, -kPi);
        EXPECT_LT(w, kPi);
        EXPECT_NEAR(std::remainder(w - a, kTwoPi), 0.0, 1e-12);
    }
    EXPECT_DOUBLE_EQ(wrap_pi(kPi), -kPi);
    EXPECT_DOUBLE_EQ(wrap_pi(-kPi), -kPi);
    EXPECT_DOUBLE_EQ(wrap_pi(1.0), 1.0);
    EXPECT_TRUE(std::isnan(wrap_pi(std::nan(""))));
}
