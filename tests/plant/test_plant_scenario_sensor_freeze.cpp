// The sensor_freeze fault (Plant::set_sensor_freeze, scenario action "sensor_freeze", LCM
// fault_injection_t ACTION_SENSOR_FREEZE): the frozen channel repeats its last value bit for bit,
// flagged valid, while a twin plant without the freeze shows the noise it would have had; the
// other channels are bit for bit those of the twin; after recover the channel is the twin's again
// (noise resumed). The scenario keys: parsed, and every bad combination refused with
// file:line: field. The LCM path: accepted with a sensor, refused without one.
#include "faults.hpp"
#include "scenario.hpp"

#include "hfplant/plant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <string>
#include <unistd.h>

namespace
{
constexpr double kPi = 3.14159265358979323846;
const std::string kRoot = HF_SOURCE_DIR;
const std::string kTanker = kRoot + "/config/vessels/shuttle_tanker.toml";

bool same_bits(double a, double b)
{
    return std::memcmp(&a, &b, sizeof a) == 0;
}

hfplant::Environment env1()
{
    hfplant::Environment e;
    e.current_speed_m_s = 1.1;
    e.current_from_rad = kPi;
    e.wind_speed_m_s = 21.0;
    e.wind_from_rad = kPi;
    return e;
}

hfplant::Plant tanker()
{
    hfplant::Plant p = hfplant::Plant::load(kTanker, env1());
    hfplant::State s;
    s.x_m = 120.0;
    s.psi_rad = kPi;
    p.set_state(s);
    return p;
}

// Step both plants by 0.1 s (the tanker's heading rate is 10 Hz) and measure.
void step2(hfplant::Plant &a, hfplant::Plant &b, hfplant::Measurement &ma, hfplant::Measurement &mb)
{
    a.step(0.1);
    b.step(0.1);
    ma = a.measure();
    mb = b.measure();
}

std::string base()
{
    return "[scenario]\n"                                      // 1
           "name = \"t\"\n"                                    // 2
           "vessel = \"config/vessels/shuttle_tanker.toml\"\n" // 3
           "mode = \"dp\"\n"                                   // 4
           "duration_s = 10.0\n"                               // 5
           "\n"                                                // 6
           "[setpoint]\n"                                      // 7
           "pos_ned_m = [0.0, 0.0]\n"                          // 8
           "heading_deg = 180.0\n"                             // 9
           "\n"                                                // 10
           "[[failure]]\n";                                    // 11, keys from 12
}

bool load(const std::string &text, hfapp::Scenario &sc, std::string &err)
{
    char tmpl[] = "/tmp/hf_scenario_freeze_XXXXXX";
    const int fd = mkstemp(tmpl);
    const std::string path = tmpl;
    std::ofstream(path) << text;
    if (fd >= 0) {
        close(fd);
    }
    const bool ok = hfapp::load_scenario(path, kRoot, sc, err);
    std::remove(path.c_str());
    if (!ok && err.rfind(path, 0) == 0) {
        err = "FILE" + err.substr(path.size()); // the test compares without the temp name
    }
    return ok;
}
} // namespace

TEST(plant_sensor_freeze, test_sensor_freeze__heading_repeats_bit_for_bit_others_unaffected)
{
    hfplant::Plant ref = tanker(), p = tanker();
    hfplant::Measurement mr, mp;
    for (int i = 0; i < 50; ++i) {
        step2(ref, p, mr, mp);
    }
    const double held = mp.heading_rad;
    ASSERT_TRUE(mp.heading_valid);
    p.set_sensor_freeze(hfplant::SensorChannel::Heading, true);
    std::set<double> ref_values;
    int fresh = 0;
    for (int i = 0; i < 200; ++i) { // 20 s frozen
        step2(ref, p, mr, mp);
        EXPECT_TRUE(mp.heading_valid);
        EXPECT_TRUE(same_bits(mp.heading_rad, held)) << "sample " << i;
        fresh += mp.heading_fresh;
        ref_values.insert(mr.heading_rad);
        // the other channels are those of the plant without the freeze, bit for bit
        EXPECT_EQ(mp.pos_valid, mr.pos_valid);
        EXPECT_EQ(mp.pos_fresh, mr.pos_fresh);
        EXPECT_TRUE(same_bits(mp.antenna_north_m, mr.antenna_north_m));
        EXPECT_TRUE(same_bits(mp.antenna_east_m, mr.antenna_east_m));
        EXPECT_TRUE(same_bits(mp.yaw_rate_rad_s, mr.yaw_rate_rad_s));
        EXPECT_TRUE(same_bits(mp.u_m_s, mr.u_m_s));
        EXPECT_TRUE(same_bits(mp.v_m_s, mr.v_m_s));
        EXPECT_TRUE(same_bits(mp.wind_speed_m_s, mr.wind_speed_m_s));
        EXPECT_TRUE(same_bits(mp.wind_from_body_rad, mr.wind_from_body_rad));
    }
    EXPECT_EQ(fresh, 200);              // still reporting at its 10 Hz
    EXPECT_GT(ref_values.size(), 190U); // the twin's compass dithers: the freeze is visible
    // recover: the channel is the twin's again (its noise resumed), every sample new
    p.set_sensor_freeze(hfplant::SensorChannel::Heading, false);
    std::set<double> after;
    for (int i = 0; i < 50; ++i) {
        step2(ref, p, mr, mp);
        EXPECT_TRUE(mp.heading_valid);
        EXPECT_TRUE(same_bits(mp.heading_rad, mr.heading_rad)) << "sample " << i;
        after.insert(mp.heading_rad);
    }
    EXPECT_EQ(after.size(), 50U);
    EXPECT_EQ(after.count(held), 0U);
}

TEST(plant_sensor_freeze, test_sensor_freeze__position_holds_fix_heading_unaffected)
{
    hfplant::Plant ref = tanker(), p = tanker();
    hfplant::Measurement mr, mp;
    for (int i = 0; i < 30; ++i) {
        step2(ref, p, mr, mp);
    }
    ASSERT_TRUE(mp.pos_valid);
    const hfplant::Measurement held = mp;
    p.set_sensor_freeze(hfplant::SensorChannel::Position, true);
    int fresh = 0;
    for (int i = 0; i < 100; ++i) {
        step2(ref, p, mr, mp);
        EXPECT_TRUE(mp.pos_valid);
        EXPECT_TRUE(same_bits(mp.north_m, held.north_m));
        EXPECT_TRUE(same_bits(mp.east_m, held.east_m));
        EXPECT_TRUE(same_bits(mp.antenna_north_m, held.antenna_north_m));
        fresh += mp.pos_fresh;
        EXPECT_TRUE(same_bits(mp.heading_rad, mr.heading_rad));
        EXPECT_TRUE(same_bits(mp.u_m_s, mr.u_m_s));
    }
    EXPECT_EQ(fresh, 10); // 1 Hz fixes, all the same
    p.set_sensor_freeze(hfplant::SensorChannel::Position, false);
    bool resumed = false; // the held fix repeats (not fresh) until the next 1 Hz fix
    int compared = 0;
    for (int i = 0; i < 30; ++i) {
        step2(ref, p, mr, mp);
        resumed = resumed || mp.pos_fresh;
        if (resumed) {
            EXPECT_TRUE(same_bits(mp.north_m, mr.north_m));
            EXPECT_TRUE(same_bits(mp.antenna_east_m, mr.antenna_east_m));
            compared++;
        } else {
            EXPECT_TRUE(same_bits(mp.north_m, held.north_m));
        }
    }
    EXPECT_GE(compared, 20);
}

TEST(plant_sensor_freeze, test_sensor_freeze__dropout_wins_then_first_valid_sample_held)
{
    hfplant::Plant p = tanker();
    hfplant::Measurement m;
    for (int i = 0; i < 10; ++i) {
        p.step(0.1);
        m = p.measure();
    }
    p.set_sensor_dropout(hfplant::SensorChannel::Heading, true);
    p.step(0.1);
    m = p.measure();
    EXPECT_FALSE(m.heading_valid);
    p.set_sensor_freeze(hfplant::SensorChannel::Heading, true); // no valid value to hold yet
    p.step(0.1);
    m = p.measure();
    EXPECT_FALSE(m.heading_valid); // the dropout wins
    EXPECT_TRUE(std::isnan(m.heading_rad));
    p.set_sensor_dropout(hfplant::SensorChannel::Heading, false);
    p.step(0.1);
    m = p.measure();
    ASSERT_TRUE(m.heading_valid);
    const double held = m.heading_rad;
    for (int i = 0; i < 30; ++i) {
        p.step(0.1);
        m = p.measure();
        EXPECT_TRUE(m.heading_valid);
        EXPECT_TRUE(same_bits(m.heading_rad, held));
    }
}

TEST(scenario_sensor_freeze, test_scenario_sensor_freeze__parsed_and_bad_combinations_refused)
{
    hfapp::Scenario sc;
    std::string err;
    ASSERT_TRUE(load(base() + "at_s = 600.0\naction = \"sensor_freeze\"\nsensor = \"heading\"\n" +
                         "[[failure]]\nat_s = 700.0\naction = \"recover\"\nsensor = \"heading\"\n",
                     sc, err))
        << err;
    ASSERT_EQ(sc.failures.size(), 2U);
    EXPECT_EQ(sc.failures[0].action, hfapp::FaultAction::SensorFreeze);
    EXPECT_EQ(sc.failures[0].sensor, hfapp::Sensor::Heading);
    EXPECT_EQ(sc.failures[0].at_s, 600.0);
    EXPECT_EQ(sc.failures[0].thruster_mask, 0U);
    EXPECT_EQ(sc.failures[1].action, hfapp::FaultAction::Recover);
    EXPECT_STREQ(hfapp::fault_action_name(hfapp::FaultAction::SensorFreeze), "sensor_freeze");

    const struct {
        const char *keys;
        const char *msg; // the start of the error
    } bad[] = {
        {"at_s = 1.0\naction = \"sensor_freeze\"\n",
         "FILE:11: failure[0]: a sensor action needs 'sensor' and no 'thrusters' or 'power_group'"},
        {"at_s = 1.0\naction = \"sensor_freeze\"\nsensor = \"heading\"\nthrusters = [1]\n",
         "FILE:11: failure[0]: a sensor action needs 'sensor'"},
        {"at_s = 1.0\naction = \"sensor_freeze\"\nsensor = \"heading\"\npower_group = 1\n",
         "FILE:11: failure[0]: a sensor action needs 'sensor'"},
        {"at_s = 1.0\naction = \"sensor_freeze\"\nsensor = \"compass\"\n",
         "FILE:14: failure[0].sensor: must be one of position, heading"},
        {"at_s = 1.0\naction = \"sensor_frozen\"\nsensor = \"heading\"\n",
         "FILE:13: failure[0].action: must be one of"},
        {"at_s = 1.0\naction = \"sensor_freeze\"\nsensor = \"heading\"\nvalue = 1.0\n",
         "FILE:15: failure[0].value"},
    };
    for (const auto &b : bad) {
        EXPECT_FALSE(load(base() + b.keys, sc, err)) << b.keys;
        EXPECT_EQ(err.rfind(b.msg, 0), 0U) << b.keys << " -> " << err;
    }
    // the action list in the message names the new action
    EXPECT_FALSE(load(base() + "at_s = 1.0\naction = \"x\"\n", sc, err));
    EXPECT_NE(err.find("sensor_freeze"), std::string::npos) << err;
}

TEST(scenario_sensor_freeze, test_fault_injection__sensor_freeze_over_lcm_needs_a_sensor)
{
    hfapp::Scenario sc;
    std::string err;
    ASSERT_TRUE(load(base() + "at_s = 1000.0\naction = \"fail\"\nthrusters = [1]\n", sc, err))
        << err;
    hfplant::Plant plant = tanker();
    hfapp::FaultSchedule fs(sc, sc.vessel.thrusters.size(), true);
    holdfast::fault_injection_t m{};
    m.action = holdfast::fault_injection_t::ACTION_SENSOR_FREEZE;
    m.sensor = holdfast::fault_injection_t::SENSOR_NONE; // no sensor: refused
    m.power_group = -1;
    m.value = std::nan("");
    fs.add_from_lcm(m);
    EXPECT_EQ(fs.rejected(), 1U);
    m.sensor = holdfast::fault_injection_t::SENSOR_HEADING;
    m.at_sim_time_us = 1000000; // 1 s
    fs.add_from_lcm(m);
    EXPECT_EQ(fs.rejected(), 1U);
    hfplant::Measurement meas;
    double t = 0.0;
    double held = std::nan("");
    for (int i = 0; i < 40; ++i) {
        t += 0.1;
        fs.apply_due(t, plant);
        plant.step(0.1);
        meas = plant.measure();
        if (t > 1.05 && std::isnan(held)) {
            held = meas.heading_rad;
        }
        if (t > 1.05) {
            EXPECT_TRUE(meas.heading_valid);
            EXPECT_TRUE(same_bits(meas.heading_rad, held));
        }
    }
    EXPECT_EQ(fs.applied(), 1U);
    // recover over LCM with the same sensor: the noise is back
    m.action = holdfast::fault_injection_t::ACTION_RECOVER;
    m.at_sim_time_us = 0;
    fs.add_from_lcm(m);
    EXPECT_EQ(fs.rejected(), 1U);
    std::set<double> after;
    for (int i = 0; i < 20; ++i) {
        t += 0.1;
        fs.apply_due(t, plant);
        plant.step(0.1);
        after.insert(plant.measure().heading_rad);
    }
    EXPECT_EQ(fs.applied(), 2U);
    EXPECT_EQ(after.size(), 20U);
}
