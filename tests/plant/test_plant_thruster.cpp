// Thruster dynamics and failures, bad input, sensors, vessel-file loading.
#include "hfplant/plant.hpp"
#include "hfplant/thruster.hpp"
#include "hfplant/vessel_data.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>

using namespace hfplant;

namespace
{
constexpr double kPi = 3.14159265358979323846;
const std::string kTanker = std::string(HF_SOURCE_DIR) + "/config/vessels/shuttle_tanker.toml";
const std::string kRov = std::string(HF_SOURCE_DIR) + "/config/vessels/rov_ukwial.toml";

ThrusterConfig azimuth()
{
    ThrusterConfig c{};
    c.type = ThrusterType::Azimuth;
    c.x_m = 100.0;
    c.y_m = 2.0;
    c.max_fwd_N = 350e3;
    c.max_rev_N = 0.0;
    c.k_thrust_N_s2 = 3.9e4;
    c.angle_min_rad = -kPi;
    c.angle_max_rad = kPi;
    c.angle_rate_rad_s = 9.0 * kPi / 180.0;
    c.speed_rate_rps_s = 100.0;
    c.time_const_s = 0.0;
    return c;
}
} // namespace

TEST(plant_thruster, test_thruster__slew_force_follows_rate_limited_actual_angle)
{
    Thruster t(azimuth());
    ThrusterCommand c;
    c.shaft_rps = 2.5;
    c.angle_rad = 0.0;
    t.command(c);
    for (int i = 0; i < 100; ++i) {
        t.step(0.1);
    }
    // now turn through 170 deg: the force turns with the azimuth at 9 deg/s
    c.angle_rad = 170.0 * kPi / 180.0;
    t.command(c);
    const double rate = 9.0 * kPi / 180.0, dt = 0.1;
    double prev = t.feedback().true_angle_rad;
    double max_side = 0.0, max_rate = 0.0, max_dir = 0.0;
    for (int i = 1; i <= 250; ++i) {
        t.step(dt);
        const ThrusterFeedback fb = t.feedback();
        EXPECT_LE(std::fabs(fb.true_angle_rad - prev), rate * dt + 1e-12);
        const double dir = std::atan2(fb.fy_N, fb.fx_N);
        EXPECT_NEAR(std::remainder(dir - fb.true_angle_rad, 2 * kPi), 0.0, 1e-9);
        max_rate = std::max(max_rate, std::fabs(fb.true_angle_rad - prev) / dt);
        max_dir = std::max(max_dir, std::fabs(std::remainder(dir - fb.true_angle_rad, 2 * kPi)));
        const double expect = std::min(rate * dt * i, 170.0 * kPi / 180.0);
        EXPECT_NEAR(fb.true_angle_rad, expect, 1e-9) << i;
        EXPECT_NEAR(std::hypot(fb.fx_N, fb.fy_N), 3.9e4 * 2.5 * 2.5, 1e-6);
        // moment of the actual force about the origin
        const Force4 f = t.force();
        EXPECT_NEAR(f[3], 100.0 * fb.fy_N - 2.0 * fb.fx_N, 1e-6);
        max_side = std::max(max_side, std::fabs(fb.fy_N));
        prev = fb.true_angle_rad;
    }
    // it pushed sideways at full thrust while passing 90 deg (the paper's azimuth transient)
    EXPECT_NEAR(max_side, 3.9e4 * 2.5 * 2.5, 1e3);
    std::printf("azimuth slew 0 -> 170 deg: max angle rate %.4f deg/s (limit 9), max |force "
                "direction - actual angle| %.1e rad, max side force %.1f kN of %.1f kN\n",
                max_rate * 180.0 / kPi, max_dir, max_side / 1e3, 3.9e4 * 2.5 * 2.5 / 1e3);
}

TEST(plant_thruster, test_thruster__full_rotation_azimuth_takes_shorter_way)
{
    Thruster t(azimuth());
    ThrusterCommand c;
    c.shaft_rps = 1.0;
    c.angle_rad = 170.0 * kPi / 180.0;
    t.command(c);
    for (int i = 0; i < 300; ++i) {
        t.step(0.1);
    }
    c.angle_rad = -170.0 * kPi / 180.0; // 20 deg away through 180
    t.command(c);
    t.step(1.0);
    EXPECT_NEAR(t.feedback().true_angle_rad, 179.0 * kPi / 180.0, 1e-9);
    t.step(2.0);
    EXPECT_NEAR(t.feedback().true_angle_rad, -170.0 * kPi / 180.0, 1e-9);
}

TEST(plant_thruster, test_thruster__rudder_limited_and_astern_gives_no_side_force)
{
    ThrusterConfig cfg = azimuth();
    cfg.type = ThrusterType::MainRudder;
    cfg.angle_min_rad = -35.0 * kPi / 180.0;
    cfg.angle_max_rad = 35.0 * kPi / 180.0;
    cfg.max_rev_N = 100e3;
    Thruster t(cfg);
    ThrusterCommand c;
    c.shaft_rps = 2.0;
    c.angle_rad = 1.2;
    t.command(c);
    for (int i = 0; i < 200; ++i) {
        t.step(0.1);
    }
    ThrusterFeedback fb = t.feedback();
    EXPECT_NEAR(fb.true_angle_rad, 35.0 * kPi / 180.0, 1e-12);
    EXPECT_TRUE(fb.fault_flags & HF_PLANT_FAULT_SATURATED);
    EXPECT_GT(fb.fy_N, 0.0);
    c.shaft_rps = -1.0;
    t.command(c);
    for (int i = 0; i < 200; ++i) {
        t.step(0.1);
    }
    fb = t.feedback();
    EXPECT_LT(fb.fx_N, 0.0);
    EXPECT_NEAR(fb.fy_N, 0.0, 1e-9);
}

TEST(plant_thruster, test_thruster__first_order_lag_and_speed_rate_limit)
{
    ThrusterConfig cfg = azimuth();
    cfg.time_const_s = 3.0;
    Thruster t(cfg);
    ThrusterCommand c;
    c.shaft_rps = 2.0;
    t.command(c);
    t.step(1e-3); // the shaft reaches 2 rev/s at once (100 rev/s^2)
    const double T0 = t.feedback().true_thrust_N, Tinf = 3.9e4 * 4.0;
    double tt = 1e-3;
    for (int i = 0; i < 100; ++i) {
        t.step(0.05);
        tt += 0.05;
        const double ref = Tinf + (T0 - Tinf) * std::exp(-(tt - 1e-3) / 3.0);
        EXPECT_NEAR(t.feedback().true_thrust_N, ref, 1e-6 * Tinf);
    }
    // slow shaft: 0.25 rev/s^2
    cfg.speed_rate_rps_s = 0.25;
    cfg.time_const_s = 0.0;
    Thruster s(cfg);
    s.command(c);
    for (int i = 1; i <= 100; ++i) {
        s.step(0.05);
        EXPECT_NEAR(s.feedback().true_shaft_rps, std::min(2.0, 0.25 * 0.05 * i), 1e-12);
    }
}

TEST(plant_thruster, test_thruster__failures_stop_stuck_feedback_lost_derate)
{
    ThrusterConfig cfg = azimuth();
    cfg.speed_rate_rps_s = 1.0;
    Thruster t(cfg);
    ThrusterCommand c;
    c.shaft_rps = 2.0;
    c.angle_rad = 0.5;
    t.command(c);
    for (int i = 0; i < 200; ++i) {
        t.step(0.1);
    }
    // feedback lost: physics continues, the report freezes
    t.fail(FailureMode::FeedbackLost, 0.0);
    c.angle_rad = -0.5;
    t.command(c);
    for (int i = 0; i < 200; ++i) {
        t.step(0.1);
    }
    ThrusterFeedback fb = t.feedback();
    EXPECT_NEAR(fb.angle_rad, 0.5, 1e-12);
    EXPECT_NEAR(fb.true_angle_rad, -0.5, 1e-12);
    EXPECT_TRUE(fb.fault_flags & HF_PLANT_FAULT_FEEDBACK_LOST);
    t.clear();
    // stuck at the last command: new commands are ignored
    t.fail(FailureMode::StuckCommand, 0.0);
    c.shaft_rps = 0.5;
    c.angle_rad = 1.5;
    t.command(c);
    for (int i = 0; i < 200; ++i) {
        t.step(0.1);
    }
    fb = t.feedback();
    EXPECT_NEAR(fb.true_shaft_rps, 2.0, 1e-12);
    EXPECT_NEAR(fb.true_angle_rad, -0.5, 1e-12);
    t.clear(); // the command given meanwhile applies
    for (int i = 0; i < 300; ++i) {
        t.step(0.1);
    }
    EXPECT_NEAR(t.feedback().true_shaft_rps, 0.5, 1e-12);
    EXPECT_NEAR(t.feedback().true_angle_rad, 1.5, 1e-12);
    // stuck angle: the speed follows, the angle does not
    t.fail(FailureMode::StuckAngle, std::numeric_limits<double>::quiet_NaN());
    c.shaft_rps = 1.5;
    c.angle_rad = 0.0;
    t.command(c);
    for (int i = 0; i < 100; ++i) {
        t.step(0.1);
    }
    EXPECT_NEAR(t.feedback().true_angle_rad, 1.5, 1e-12);
    EXPECT_NEAR(t.feedback().true_shaft_rps, 1.5, 1e-12);
    t.clear();
    // derate to 30 %
    t.fail(FailureMode::Derate, 0.3);
    c.shaft_rps = 3.0;
    t.command(c);
    for (int i = 0; i < 300; ++i) {
        t.step(0.1);
    }
    EXPECT_NEAR(t.feedback().true_thrust_N, 0.3 * 350e3, 1e-6);
    t.clear();
    // stop: no thrust, shaft spins down, flagged
    t.fail(FailureMode::Stop, 0.0);
    for (int i = 0; i < 100; ++i) {
        t.step(0.1);
    }
    fb = t.feedback();
    EXPECT_EQ(fb.true_thrust_N, 0.0);
    EXPECT_EQ(fb.true_shaft_rps, 0.0);
    EXPECT_TRUE(fb.fault_flags & HF_PLANT_FAULT_FAILED);
}

TEST(plant_thruster, test_thruster__bad_commands_give_zero_thrust_never_nan)
{
    Thruster t(azimuth());
    const double bad[] = {std::numeric_limits<double>::quiet_NaN(),
                          std::numeric_limits<double>::infinity(),
                          -std::numeric_limits<double>::infinity()};
    ThrusterCommand c;
    c.shaft_rps = 2.0;
    t.command(c);
    for (int i = 0; i < 50; ++i) {
        t.step(0.1);
    }
    for (double b : bad) {
        c.shaft_rps = b;
        c.angle_rad = b;
        t.command(c);
        for (int i = 0; i < 50; ++i) {
            t.step(0.1);
            const Force4 f = t.force();
            for (double v : f) {
                ASSERT_TRUE(std::isfinite(v));
            }
        }
        EXPECT_TRUE(t.feedback().fault_flags & HF_PLANT_FAULT_BAD_COMMAND);
        EXPECT_EQ(t.feedback().true_shaft_rps, 0.0);
    }
    EXPECT_EQ(t.feedback().bad_commands, 3u);
    // out of range: clamped to the rating, flagged
    c.shaft_rps = 1e6;
    c.angle_rad = 0.0;
    t.command(c);
    for (int i = 0; i < 50; ++i) {
        t.step(0.1);
    }
    EXPECT_NEAR(t.feedback().true_thrust_N, 350e3, 1e-6);
    EXPECT_TRUE(t.feedback().fault_flags & HF_PLANT_FAULT_SATURATED);
    // non-reversible azimuth: negative speed refused down to zero
    c.shaft_rps = -3.0;
    t.command(c);
    for (int i = 0; i < 50; ++i) {
        t.step(0.1);
    }
    EXPECT_EQ(t.feedback().true_thrust_N, 0.0);
}

TEST(plant_thruster, test_plant__random_garbage_commands_keep_state_finite)
{
    Environment e;
    e.current_speed_m_s = 1.1;
    e.wind_speed_m_s = 21.0;
    e.hs_m = 0.5;
    e.second_order = SecondOrder::Full;
    e.first_order = true;
    Plant p = Plant::load(kTanker, e);
    std::mt19937_64 g(9);
    std::uniform_real_distribution<double> u(-1e3, 1e3);
    const double specials[] = {std::numeric_limits<double>::quiet_NaN(),
                               std::numeric_limits<double>::infinity(), 1e300, -1e300};
    std::vector<ThrusterCommand> cmd(p.thruster_count());
    for (int k = 0; k < 200; ++k) {
        for (auto &c : cmd) {
            c.shaft_rps = (g() % 4 == 0) ? specials[g() % 4] : u(g);
            c.angle_rad = (g() % 4 == 0) ? specials[g() % 4] : u(g);
        }
        p.set_thruster_commands(cmd.data(), cmd.size());
        p.step(1.0);
        const State s = p.state();
        for (double v : {s.x_m, s.y_m, s.psi_rad, s.u_m_s, s.v_m_s, s.r_rad_s}) {
            ASSERT_TRUE(std::isfinite(v));
        }
        for (std::size_t i = 0; i < p.thruster_count(); ++i) {
            const ThrusterFeedback fb = p.thruster_feedback(i);
            const ThrusterConfig &c = p.vessel().vessel.thrusters[i];
            ASSERT_TRUE(std::isfinite(fb.true_thrust_N));
            ASSERT_LE(fb.true_thrust_N, c.max_fwd_N + 1e-6);
            ASSERT_GE(fb.true_thrust_N, -c.max_rev_N - 1e-6);
        }
        const Measurement m = p.measure();
        ASSERT_TRUE(!m.pos_valid || std::isfinite(m.north_m));
    }
    // non-finite steps are refused
    const State before = p.state();
    p.step(std::numeric_limits<double>::quiet_NaN());
    p.step(-1.0);
    EXPECT_EQ(p.state().time_s, before.time_s);
}

// ---- sensors ---------------------------------------------------------------------------------

TEST(plant_sensors, test_sensors__noise_free_position_is_origin_with_wf_motion)
{
    Environment e;
    e.hs_m = 2.0;
    e.tp_s = 9.0;
    e.wave_from_rad = 2.0;
    e.first_order = true;
    Options o;
    o.sensor_noise = false;
    Plant p(load_vessel_data(kTanker), e, o);
    State s;
    s.x_m = 5.0;
    s.y_m = -3.0;
    s.psi_rad = 0.4;
    p.set_state(s);
    p.step(13.0);
    const Measurement m = p.measure();
    const WaveMotion w = p.wave_motion();
    const State t = p.state();
    ASSERT_TRUE(m.pos_valid && m.heading_valid);
    EXPECT_GT(std::fabs(w.surge_m) + std::fabs(w.sway_m), 1e-3); // WF motion present
    const double c = std::cos(t.psi_rad), sn = std::sin(t.psi_rad);
    EXPECT_NEAR(m.north_m, t.x_m + c * w.surge_m - sn * w.sway_m, 1e-9);
    EXPECT_NEAR(m.east_m, t.y_m + sn * w.surge_m + c * w.sway_m, 1e-9);
    EXPECT_NEAR(m.heading_rad, t.psi_rad + w.yaw_rad, 1e-12);
    // the antenna sits at its lever arm from the origin (rotated by the total heading)
    const double a[3] = {-110.0, 0.0, -45.0};
    const double h = m.heading_rad;
    EXPECT_NEAR(m.antenna_north_m - m.north_m, std::cos(h) * a[0] - std::sin(h) * a[1], 1e-9);
    EXPECT_NEAR(m.antenna_east_m - m.east_m, std::sin(h) * a[0] + std::cos(h) * a[1], 1e-9);
}

TEST(plant_sensors, test_sensors__noise_statistics_rates_and_dropouts)
{
    Plant p = Plant::load(kTanker, Environment());
    const SensorParams &sp = p.vessel().sensors;
    int fresh = 0, n = 0;
    double s2 = 0.0;
    const int steps = 36000; // 1 hour at 10 Hz
    for (int i = 0; i < steps; ++i) {
        p.step(0.1);
        const Measurement m = p.measure();
        if (m.heading_fresh) {
            s2 += m.heading_rad * m.heading_rad;
            ++n;
        }
        if (m.pos_fresh) {
            ++fresh;
        }
    }
    EXPECT_NEAR(fresh, 3600, 2); // 1 Hz position
    EXPECT_EQ(n, steps);         // 10 Hz heading
    EXPECT_NEAR(std::sqrt(s2 / n), sp.heading_sigma_rad, 0.05 * sp.heading_sigma_rad);
    p.set_sensor_dropout(SensorChannel::Position, true);
    p.step(1.0);
    Measurement m = p.measure();
    EXPECT_FALSE(m.pos_valid);
    EXPECT_TRUE(std::isnan(m.north_m));
    p.set_sensor_dropout(SensorChannel::Position, false);
    p.step(1.0);
    m = p.measure();
    EXPECT_TRUE(m.pos_valid);
    EXPECT_TRUE(m.wind_valid);
    EXPECT_FALSE(m.depth_valid);
}

TEST(plant_sensors, test_sensors__position_noise_has_white_plus_gauss_markov_variance)
{
    Plant p = Plant::load(kTanker, Environment());
    const SensorParams &sp = p.vessel().sensors;
    double s2 = 0.0;
    int n = 0;
    for (int i = 0; i < 20 * 3600; ++i) {
        p.step(1.0);
        const Measurement m = p.measure();
        if (m.pos_valid && m.pos_fresh) {
            const double dn = m.antenna_north_m - (-110.0);
            s2 += dn * dn;
            ++n;
        }
    }
    const double expect = sp.pos_sigma_m * sp.pos_sigma_m + sp.pos_gm_sigma_m * sp.pos_gm_sigma_m;
    EXPECT_GT(n, 19 * 3600); // dropouts are rare
    EXPECT_LT(n, 20 * 3600); // but they happen (about one per hour, 10 s long)
    EXPECT_NEAR(s2 / n, expect, 0.15 * expect);
}

// ---- vessel files ----------------------------------------------------------------------------

namespace
{
std::string slurp(const std::string &path)
{
    std::ifstream f(path);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}
std::string write_tmp(const std::string &text, const char *tag)
{
    const std::string path = std::string("/tmp/hfplant_test_") + tag + ".toml";
    std::ofstream(path) << text;
    return path;
}
} // namespace

TEST(plant_vessel, test_vessel__shipped_files_load)
{
    const VesselData t = load_vessel_data(kTanker);
    EXPECT_EQ(t.kind, VesselKind::Tanker3);
    EXPECT_EQ(t.vessel.thrusters.size(), 6u);
    EXPECT_NEAR(t.tanker.mass_kg, 1025.0 * 1.78e5, 1.0);
    const VesselData r = load_vessel_data(kRov);
    EXPECT_EQ(r.kind, VesselKind::Rov4);
    EXPECT_EQ(r.vessel.thrusters.size(), 6u);
}

TEST(plant_vessel, test_vessel__bad_plant_sections_are_refused_with_location)
{
    const std::string base = slurp(kTanker);
    struct Case {
        std::string from, to, expect;
    } cases[] = {
        {"cy_crossflow = 0.65", "cy_crossflow = 0.65\ncy_crosflow = 1.0", "unknown key"},
        {"iz_kg_m2 = ", "iz_kg_m2 = -", "out of range"},
        {"model = \"tanker3\"", "model = \"barge\"", "model"},
        {"pos_rate_hz = 1.0", "pos_rate_hz = nan", "finite"},
        {"[plant.rao]", "[plant.raos]", "plant.raos: unknown table"},
        // a key of the other model's hull, a sub-table, a missing table, a wrong type
        {"\nx_udot = ", "\nz_wdot = -1.0\nx_udot = ", "plant.hull.z_wdot: unknown key"},
        {"[plant.rao]", "[plant.hull.extra]\nx = 1\n[plant.rao]",
         "plant.hull.extra: unknown table"},
        {"[plant.sensors]", "[plant.sensor]", "plant.sensor: unknown table"},
        {"pos_rate_hz = 1.0", "pos_rate_hz = \"1\"", "plant.sensors.pos_rate_hz: must be a number"},
    };
    for (const Case &c : cases) {
        std::string text = base;
        const std::size_t at = text.find(c.from);
        ASSERT_NE(at, std::string::npos) << c.from;
        text.replace(at, c.from.size(), c.to);
        const std::string path = write_tmp(text, "bad");
        try {
            load_vessel_data(path);
            ADD_FAILURE() << "accepted: " << c.to;
        } catch (const Error &e) {
            EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
        }
    }
    EXPECT_THROW(load_vessel_data("/nonexistent/vessel.toml"), Error);
}

TEST(plant_vessel, test_plant__bad_environment_and_options_are_refused)
{
    const VesselData d = load_vessel_data(kTanker);
    Environment e;
    e.current_speed_m_s = -1.0;
    EXPECT_THROW(Plant(d, e), Error);
    e = Environment();
    e.wind_from_rad = std::numeric_limits<double>::infinity();
    EXPECT_THROW(Plant(d, e), Error);
    Options o;
    o.internal_dt_s = 0.0;
    EXPECT_THROW(Plant(d, Environment(), o), Error);
    Plant p(d, Environment());
    State s;
    s.x_m = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THROW(p.set_state(s), Error);
}
