// The scenario keys of the wind gusts ([environment.wind] gust_spectrum, gust_transverse_ratio,
// gust_components): read with their defaults, and each bad value refused with file:line: field.
#include "scenario.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>

namespace
{
const std::string kRoot = HF_SOURCE_DIR;

std::string base(const std::string &wind_extra)
{
    return "[scenario]\n"                                      // 1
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
           "from_deg = 180.0\n" +                              // 15
           wind_extra;                                         // 16..
}

bool load(const std::string &text, hfapp::Scenario &sc, std::string &err, std::string &path)
{
    char tmpl[] = "/tmp/hf_scenario_wind_XXXXXX";
    const int fd = mkstemp(tmpl);
    path = tmpl;
    std::ofstream(path) << text;
    if (fd >= 0) {
        close(fd);
    }
    const bool ok = hfapp::load_scenario(path, kRoot, sc, err);
    std::remove(path.c_str());
    return ok;
}
} // namespace

TEST(scenario_wind, test_scenario_wind__gust_keys_default_to_steady_wind)
{
    hfapp::Scenario sc;
    std::string err, path;
    ASSERT_TRUE(load(base(""), sc, err, path)) << err;
    EXPECT_EQ(sc.env.wind.gust_spectrum, "none");
    EXPECT_EQ(sc.env.wind.gust_transverse_ratio, 0.0);
    EXPECT_EQ(sc.env.wind.gust_components, 200);
    ASSERT_TRUE(load(base("gust_spectrum = \"npd\"\ngust_transverse_ratio = 0.8\n"
                          "gust_components = 300\n"),
                     sc, err, path))
        << err;
    EXPECT_EQ(sc.env.wind.gust_spectrum, "npd");
    EXPECT_EQ(sc.env.wind.gust_transverse_ratio, 0.8);
    EXPECT_EQ(sc.env.wind.gust_components, 300);
    ASSERT_TRUE(load(base("gust_spectrum = \"davenport\"\n"), sc, err, path)) << err;
    EXPECT_EQ(sc.env.wind.gust_spectrum, "davenport");
}

TEST(scenario_wind, test_scenario_wind__bad_gust_keys_refused_with_file_line_field)
{
    const struct {
        const char *extra;
        const char *msg; // after "path:16: "
    } cases[] = {
        {"gust_spectrum = \"harris\"\n",
         "environment.wind.gust_spectrum: must be \"none\", \"npd\" or \"davenport\", got "
         "\"harris\""},
        {"gust_spectrum = 3\n", "environment.wind.gust_spectrum"},
        {"gust_transverse_ratio = 1.5\n",
         "environment.wind.gust_transverse_ratio: 1.5 out of range [0, 1]"},
        {"gust_transverse_ratio = nan\n", "environment.wind.gust_transverse_ratio"},
        {"gust_components = 0\n", "environment.wind.gust_components: 0 out of range [1, 1000]"},
        {"gust_components = 2.5\n", "environment.wind.gust_components: must be an integer"},
        {"gust_spectra = \"npd\"\n", "environment.wind.gust_spectra: unknown key"},
    };
    for (const auto &c : cases) {
        hfapp::Scenario sc;
        std::string err, path;
        EXPECT_FALSE(load(base(c.extra), sc, err, path)) << c.extra;
        EXPECT_EQ(err.rfind(path + ":16: ", 0), 0u) << err;
        EXPECT_NE(err.find(c.msg), std::string::npos) << err;
    }
}
