// Scenario loader of hf-plant: the committed scenario files load with the paper's values, and
// each kind of bad file is refused with a message naming the file, the line and the field.
#include "scenario.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <unistd.h>

namespace
{

const std::string kRoot = HF_SOURCE_DIR;
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

hfapp::Scenario load_ok(const std::string &rel)
{
    hfapp::Scenario sc;
    std::string err;
    EXPECT_TRUE(hfapp::load_scenario(kRoot + "/" + rel, kRoot, sc, err)) << err;
    EXPECT_EQ(err, "");
    return sc;
}

// A small valid DP scenario; tests replace one line of it to make it bad.
const std::string kBase = "[scenario]\n"                                      // 1
                          "name = \"t\"\n"                                    // 2
                          "vessel = \"config/vessels/shuttle_tanker.toml\"\n" // 3
                          "mode = \"dp\"\n"                                   // 4
                          "duration_s = 10.0\n"                               // 5
                          "dt_s = 0.1\n"                                      // 6
                          "meas_period_s = 0.5\n"                             // 7
                          "\n"                                                // 8
                          "[setpoint]\n"                                      // 9
                          "pos_ned_m = [0.0, 0.0]\n"                          // 10
                          "heading_deg = 180.0\n"                             // 11
                          "\n"                                                // 12
                          "[environment.wind]\n"                              // 13
                          "speed_m_s = 21.0\n"                                // 14
                          "from_deg = 180.0\n"                                // 15
                          "\n"                                                // 16
                          "[[failure]]\n"                                     // 17
                          "at_s = 5.0\n"                                      // 18
                          "action = \"fail\"\n"                               // 19
                          "thrusters = [6]\n";                                // 20

class TempFile
{
  public:
    explicit TempFile(const std::string &text)
    {
        char tmpl[] = "/tmp/hf_scenario_XXXXXX";
        const int fd = mkstemp(tmpl);
        path_ = tmpl;
        std::ofstream(path_) << text;
        if (fd >= 0) {
            close(fd);
        }
    }
    ~TempFile()
    {
        std::remove(path_.c_str());
    }
    const std::string &path() const
    {
        return path_;
    }

  private:
    std::string path_;
};

// Replace line `line` (1-based) of kBase by `repl` (which may hold several lines or none).
std::string with_line(int line, const std::string &repl)
{
    std::string out;
    size_t pos = 0;
    for (int l = 1; pos < kBase.size(); ++l) {
        const size_t end = kBase.find('\n', pos);
        const std::string cur = kBase.substr(pos, end - pos + 1);
        out += (l == line) ? repl + (repl.empty() ? "" : "\n") : cur;
        pos = end + 1;
    }
    return out;
}

std::string load_err(const std::string &text, std::string *path_out = nullptr)
{
    TempFile f(text);
    hfapp::Scenario sc;
    std::string err;
    EXPECT_FALSE(hfapp::load_scenario(f.path(), kRoot, sc, err)) << "accepted:\n" << text;
    if (path_out) {
        *path_out = f.path();
    }
    return err;
}

} // namespace

TEST(scenario, test_scenario__base_text_is_valid)
{
    TempFile f(kBase);
    hfapp::Scenario sc;
    std::string err;
    ASSERT_TRUE(hfapp::load_scenario(f.path(), kRoot, sc, err)) << err;
    EXPECT_EQ(sc.failures.size(), 1u);
    EXPECT_EQ(sc.failures[0].thruster_mask, 1u << 5); // id 6 is index 5
    EXPECT_EQ(sc.failures[0].line, 17u);
    EXPECT_DOUBLE_EQ(sc.env.wind.from_rad, kPi);
}

TEST(scenario, test_scenario__tanker_env_files_match_dp_tanker_environments)
{
    const char *envs[] = {"1", "2", "3"};
    const double current_from[] = {180.0, 160.0, 145.0};
    for (int e = 0; e < 3; ++e) {
        for (const char *fc : {"all", "wsf", "no6"}) {
            const auto sc =
                load_ok(std::string("config/scenarios/tanker_env") + envs[e] + "_" + fc + ".toml");
            EXPECT_EQ(sc.mode, hfapp::Mode::Dp);
            EXPECT_EQ(sc.vessel.thrusters.size(), 6u);
            EXPECT_DOUBLE_EQ(sc.env.waves.hs_m, 0.5);
            EXPECT_DOUBLE_EQ(sc.env.waves.tp_s, 8.64);
            EXPECT_DOUBLE_EQ(sc.env.waves.gamma, 1.0);
            EXPECT_NEAR(sc.env.waves.from_rad, 180.0 * kDeg, 1e-12);
            EXPECT_DOUBLE_EQ(sc.env.wind.speed_m_s, 21.0);
            EXPECT_NEAR(sc.env.wind.from_rad, 180.0 * kDeg, 1e-12);
            EXPECT_DOUBLE_EQ(sc.env.current.speed_m_s, 1.1);
            EXPECT_NEAR(sc.env.current.from_rad, current_from[e] * kDeg, 1e-12);
            // the BLS (control point 120 m ahead) starts on its set point, heading 180 deg
            const double psi = sc.initial_pose[2];
            EXPECT_NEAR(sc.initial_pose[0] + 120.0 * std::cos(psi), sc.setpoint_ned_m[0], 1e-9);
            EXPECT_NEAR(sc.initial_pose[1] + 120.0 * std::sin(psi), sc.setpoint_ned_m[1], 1e-9);
            const std::string f = fc;
            if (f == "all") {
                EXPECT_TRUE(sc.failures.empty());
            } else {
                ASSERT_EQ(sc.failures.size(), 1u);
                EXPECT_EQ(sc.failures[0].action, hfapp::FaultAction::Fail);
                EXPECT_DOUBLE_EQ(sc.failures[0].at_s, 0.0);
                // wsf: power group 1 = No.1 + No.3 (indices 0, 2); no6: index 5
                EXPECT_EQ(sc.failures[0].thruster_mask, f == "wsf" ? 0x5u : 0x20u);
            }
        }
    }
}

TEST(scenario, test_scenario__rov_track_files_match_rov_walsh_track)
{
    const double wp[6][3] = {{10, 10, 0},   {10, 90, 90}, {30, 90, 0},
                             {30, 10, 270}, {60, 10, 0},  {60, 90, 90}};
    for (const char *fc : {"all", "t3"}) {
        const auto sc = load_ok(std::string("config/scenarios/rov_track_") + fc + ".toml");
        EXPECT_EQ(sc.mode, hfapp::Mode::Track);
        ASSERT_EQ(sc.waypoints.size(), 6u);
        for (int i = 0; i < 6; ++i) {
            EXPECT_DOUBLE_EQ(sc.waypoints[static_cast<size_t>(i)].north_m, wp[i][0]);
            EXPECT_DOUBLE_EQ(sc.waypoints[static_cast<size_t>(i)].east_m, wp[i][1]);
            EXPECT_NEAR(sc.waypoints[static_cast<size_t>(i)].heading_rad, wp[i][2] * kDeg, 1e-12);
        }
        EXPECT_DOUBLE_EQ(sc.env.current.speed_m_s, 0.3);
        EXPECT_NEAR(sc.env.current.from_rad, 135.0 * kDeg, 1e-12);
        EXPECT_DOUBLE_EQ(sc.initial_pose[0], 10.0);
        EXPECT_DOUBLE_EQ(sc.initial_pose[1], 10.0);
        if (std::string(fc) == "t3") {
            ASSERT_EQ(sc.failures.size(), 1u);
            EXPECT_EQ(sc.failures[0].thruster_mask, 1u << 2); // id 3 is index 2
        } else {
            EXPECT_TRUE(sc.failures.empty());
        }
    }
}

struct BadCase {
    int line; // line of kBase to replace (0 = append)
    const char *replacement;
    const char *expect; // expected message after "<file>:"
};

TEST(scenario, test_scenario__bad_files_name_file_line_and_field)
{
    const BadCase cases[] = {
        {14, "speeed_m_s = 21.0", "14: environment.wind.speeed_m_s: unknown key"},
        {13, "[environment.wnd]", "13: environment.wnd: unknown table"},
        {14, "speed_m_s = nan", "14: environment.wind.speed_m_s: must be finite"},
        {14, "speed_m_s = -3.0", "14: environment.wind.speed_m_s: -3 out of range"},
        {14, "speed_m_s = \"fast\"", "14: environment.wind.speed_m_s: must be a number"},
        {5, "", "1: scenario: missing key 'duration_s'"},
        {4, "mode = \"hover\"", "4: scenario.mode: must be \"dp\" or \"track\""},
        {3, "vessel = \"no/such.toml\"", "3: scenario.vessel: file 'no/such.toml' not found"},
        {7, "meas_period_s = 0.25", "7: scenario.meas_period_s: must be a positive whole multiple"},
        {10, "pos_ned_m = [0.0]", "10: setpoint.pos_ned_m: has 1 elements, expected 2"},
        {20, "thrusters = [9]", "20: failure[0].thrusters: no thruster with id 9"},
        {20, "power_group = 7",
         "20: failure[0].power_group: no thruster of the vessel is in power group 7"},
        {20, "thrusters = [6]\npower_group = 1", "17: failure[0]: give exactly one of"},
        {19, "action = \"explode\"", "19: failure[0].action: must be one of"},
        {19, "action = \"sensor_dropout\"", "17: failure[0]: a sensor action needs 'sensor'"},
        {0, "[[thrust]]\nat_s = 0.0\nthrust_N = [1.0, 2.0]",
         "23: thrust[0].thrust_N: has 2 elements, expected 6"},
        {0, "[[waypoint]]\nnorth_m = 1.0\neast_m = 1.0\nheading_deg = 0.0",
         "21: waypoint[0]: waypoints need mode \"track\""},
        {0, "extra = 1", "21: failure[0].extra: unknown key"},
        {1, "extra = 1\n[scenario]", "1: extra: unknown key"},
    };
    for (const auto &c : cases) {
        const std::string text =
            c.line == 0 ? kBase + c.replacement + "\n" : with_line(c.line, c.replacement);
        std::string path;
        const std::string err = load_err(text, &path);
        EXPECT_EQ(err.rfind(path + ":", 0), 0u) << "message does not start with the file: " << err;
        EXPECT_NE(err.find(path + ":" + c.expect), std::string::npos)
            << "expected '" << c.expect << "' in: " << err;
    }
}

TEST(scenario, test_scenario__syntax_error_and_missing_file)
{
    std::string path;
    const std::string err = load_err(with_line(6, "dt_s = = 0.1"), &path);
    EXPECT_EQ(err.rfind(path + ":6:", 0), 0u) << err;

    hfapp::Scenario sc;
    std::string err2;
    EXPECT_FALSE(hfapp::load_scenario("/nonexistent/x.toml", kRoot, sc, err2));
    EXPECT_NE(err2.find("/nonexistent/x.toml"), std::string::npos) << err2;
}

TEST(scenario, test_scenario__non_ascii_outside_a_string_is_refused_with_its_line)
{
    // toml++ 3.x reaches __builtin_unreachable on some non-ASCII characters where whitespace may
    // stand; the reader refuses them first, also after a quote inside a bare value (`1"..."`,
    // not a string) -- both found by fuzzing (tests/fuzz/regress/fuzz_plant_scenario)
    for (const char *line : {"dt_s = 0.1 \u00f1", "dt_s = 1\"\u00f1\"", "dt_s = 1'\u00f1'"}) {
        std::string path;
        const std::string err = load_err(with_line(6, line), &path);
        EXPECT_EQ(err.rfind(path + ":6: non-ASCII character outside a string", 0), 0u)
            << line << ": " << err;
    }
    // in a string or a comment it is fine
    const std::string ok = with_line(6, "dt_s = 0.1 # \u00f1");
    TempFile f(ok);
    hfapp::Scenario sc;
    std::string err;
    EXPECT_TRUE(hfapp::load_scenario(f.path(), kRoot, sc, err)) << err;
}

TEST(scenario, test_scenario__track_needs_two_waypoints)
{
    const std::string text = with_line(4, "mode = \"track\"");
    const std::string err = load_err(text);
    EXPECT_NE(err.find("needs 2..32 [[waypoint]] tables, found 0"), std::string::npos) << err;
}

TEST(scenario, test_scenario__bad_vessel_file_is_named)
{
    // a vessel file with a broken thruster: the message names the vessel file and its field
    std::ifstream in(kRoot + "/config/vessels/shuttle_tanker.toml");
    std::string vessel((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto at = vessel.find("max_thrust_fwd_N = 300e3");
    ASSERT_NE(at, std::string::npos);
    vessel.replace(at, 24, "max_thrust_fwd_N = nan");
    TempFile vf(vessel);
    std::string base = with_line(3, "vessel = \"" + vf.path() + "\"");
    const std::string err = load_err(base);
    EXPECT_NE(err.find(vf.path()), std::string::npos) << err;
    EXPECT_NE(err.find("max_thrust_fwd_N"), std::string::npos) << err;
}
