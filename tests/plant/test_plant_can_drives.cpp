// The plant's emulated CAN thruster drives (plant_sim/app/can_drives.hpp, docs/can-drives.md):
// what a drive refuses and counts, that a refused frame leaves the last valid command, the
// watchdog ramp against its analytic time and rate, resuming, the heartbeat, and the feedback
// and status frames decoded with the protocol codec. Frames are built with the codec's pack
// functions (checked against the DBC in tests/can) or bit by bit where the codec would refuse.
#include "can_drives.hpp"

#include "hfplant/plant.hpp"
#include "hfplant/vessel_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace
{

using hfapp::CanDrive;
using hfapp::CanDriveBus;
using hfapp::DriveConfig;
using hfapp::Reject;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = 3.14159265358979323846 / 180.0;

std::vector<hfplant::ThrusterConfig> tanker()
{
    return hfplant::load_vessel_file(std::string(HF_SOURCE_DIR) +
                                     "/config/vessels/shuttle_tanker.toml")
        .thrusters;
}

// Tanker thruster indices (vessel file order).
constexpr uint8_t kBowTunnel = 0; // 300 kN both ways, k 2.45e4
constexpr uint8_t kBowAzi = 2;    // 350 kN ahead, 0 astern, full rotation
constexpr uint8_t kMain = 5;      // 1500 kN ahead, 900 kN astern, rudder +-35 deg, k 6.7e5

hf_can_frame_t thrust_frame(uint8_t i, double thrust_N, double angle_rad, uint8_t counter,
                            bool enable = true)
{
    hf_can_thr_cmd_t c{};
    c.thruster = i;
    c.sp_mode = HF_CAN_SP_THRUST;
    c.thrust_N = static_cast<float>(thrust_N);
    c.speed_rps = std::numeric_limits<float>::quiet_NaN();
    c.angle_rad = static_cast<float>(angle_rad);
    c.enable = enable;
    c.ctrl_mode = HF_CAN_MODE_DP;
    c.counter = counter;
    hf_can_frame_t f{};
    EXPECT_EQ(hf_can_pack_thr_cmd(&c, &f), HF_CAN_OK);
    return f;
}

hf_can_frame_t speed_frame(uint8_t i, double speed_rps, uint8_t counter)
{
    hf_can_thr_cmd_t c{};
    c.thruster = i;
    c.sp_mode = HF_CAN_SP_SPEED;
    c.thrust_N = std::numeric_limits<float>::quiet_NaN();
    c.speed_rps = static_cast<float>(speed_rps);
    c.angle_rad = 0.0F;
    c.enable = true;
    c.ctrl_mode = HF_CAN_MODE_DP;
    c.counter = counter;
    hf_can_frame_t f{};
    EXPECT_EQ(hf_can_pack_thr_cmd(&c, &f), HF_CAN_OK);
    return f;
}

hf_can_frame_t heartbeat(uint8_t n, uint8_t counter)
{
    hf_can_heartbeat_t h{};
    h.enabled_mask = static_cast<uint16_t>((1u << n) - 1u);
    h.available_mask = h.enabled_mask;
    h.ctrl_mode = HF_CAN_MODE_DP;
    h.health = HF_CAN_HEALTH_OK;
    h.n_thrusters = n;
    h.counter = counter;
    hf_can_frame_t f{};
    EXPECT_EQ(hf_can_pack_heartbeat(&h, &f), HF_CAN_OK);
    return f;
}

// Re-seal a hand-edited frame with a correct CRC (the check is then the codec's range check).
void reseal(hf_can_frame_t &f)
{
    f.data[HF_CAN_CRC_BYTE] = hf_can_frame_crc(f.id, f.data);
}

// The speed a thrust set point gives: thrust = k n|n| (the plant's thruster law).
double rps_of(double thrust_N, double k)
{
    return std::copysign(std::sqrt(std::fabs(thrust_N) / k), thrust_N);
}

double thrust_of(const hfplant::ThrusterCommand &c, double k)
{
    return k * c.shaft_rps * std::fabs(c.shaft_rps);
}

uint64_t rej(const CanDrive &d, Reject r)
{
    return d.counters().rejected[static_cast<std::size_t>(r)];
}

constexpr double kNoHb = std::numeric_limits<double>::infinity();

} // namespace

TEST(PlantCan, test_plant_can__valid_thrust_and_speed_commands_set_the_thruster)
{
    const auto thr = tanker();
    CanDrive d(kMain, thr[kMain], DriveConfig{});
    // no command yet: zero speed, angle held, NO_COMMAND
    hfplant::ThrusterCommand out = d.output(0.0, kNoHb);
    EXPECT_EQ(out.shaft_rps, 0.0);
    EXPECT_TRUE(std::isnan(out.angle_rad));
    EXPECT_TRUE(d.fault_bits(hfplant::ThrusterFeedback{}, false) & HF_CAN_FAULT_NO_COMMAND);

    ASSERT_EQ(d.on_command(thrust_frame(kMain, 600e3, 10.0 * kDeg, 0), 0.0), HF_CAN_OK);
    out = d.output(0.0, kNoHb);
    EXPECT_NEAR(out.shaft_rps, rps_of(600e3, 6.7e5), 1e-6);
    EXPECT_NEAR(thrust_of(out, 6.7e5), 600e3, 1.0); // within the wire's 0.25 N step
    EXPECT_NEAR(out.angle_rad, 10.0 * kDeg, 1e-4);
    EXPECT_TRUE(out.enabled);
    EXPECT_EQ(d.fault_bits(hfplant::ThrusterFeedback{}, false), 0);

    ASSERT_EQ(d.on_command(speed_frame(kMain, -0.9, 1), 0.1), HF_CAN_OK);
    out = d.output(0.1, kNoHb);
    EXPECT_NEAR(out.shaft_rps, -0.9, 1e-5); // speed set points pass through
    ASSERT_EQ(d.on_command(thrust_frame(kMain, 300e3, 0.0, 2, false), 0.2), HF_CAN_OK);
    EXPECT_FALSE(d.output(0.2, kNoHb).enabled); // Enable = stop
    EXPECT_EQ(d.counters().accepted, 3u);
    EXPECT_EQ(d.counters().rejected_total(), 0u);
}

TEST(PlantCan, test_plant_can__bad_crc_rejected_counted_last_valid_kept)
{
    const auto thr = tanker();
    CanDrive d(kMain, thr[kMain], DriveConfig{});
    ASSERT_EQ(d.on_command(thrust_frame(kMain, 500e3, 0.1, 0), 0.0), HF_CAN_OK);
    const hfplant::ThrusterCommand before = d.output(0.0, kNoHb);
    for (int k = 0; k < 5; ++k) {
        hf_can_frame_t bad = thrust_frame(kMain, 1.2e6, -0.3, static_cast<uint8_t>(1 + k));
        bad.data[HF_CAN_CRC_BYTE] ^= 0x01;
        EXPECT_EQ(d.on_command(bad, 0.1 * k), HF_CAN_E_CRC);
        const hfplant::ThrusterCommand now = d.output(0.1 * k, kNoHb);
        EXPECT_EQ(now.shaft_rps, before.shaft_rps);
        EXPECT_EQ(now.angle_rad, before.angle_rad);
    }
    EXPECT_EQ(rej(d, Reject::Crc), 5u);
    EXPECT_EQ(d.counters().rejected_total(), 5u);
    EXPECT_TRUE(d.fault_bits(hfplant::ThrusterFeedback{}, false) & HF_CAN_FAULT_BAD_COMMAND);
    // the refused frames took no counter value: the next genuine one (+1) is accepted and
    // clears BAD_COMMAND
    ASSERT_EQ(d.on_command(thrust_frame(kMain, 400e3, 0.1, 1), 0.5), HF_CAN_OK);
    EXPECT_EQ(d.counters().lost, 0u);
    EXPECT_FALSE(d.fault_bits(hfplant::ThrusterFeedback{}, false) & HF_CAN_FAULT_BAD_COMMAND);
    // a frame for another thruster's identifier under this one's CRC: the data ID catches it
    hf_can_frame_t moved = thrust_frame(kMain - 1, 100e3, 0.0, 2);
    moved.id = HF_CAN_ID_THR_CMD + kMain;
    EXPECT_EQ(d.on_command(moved, 0.6), HF_CAN_E_CRC);
    // a wrong length
    hf_can_frame_t shortf = thrust_frame(kMain, 100e3, 0.0, 2);
    shortf.len = 7;
    EXPECT_EQ(d.on_command(shortf, 0.6), HF_CAN_E_DLC);
    EXPECT_EQ(rej(d, Reject::Length), 1u);
    EXPECT_EQ(rej(d, Reject::Crc), 6u);
    EXPECT_NEAR(d.output(0.6, kNoHb).shaft_rps, rps_of(400e3, 6.7e5), 1e-6);
}

TEST(PlantCan, test_plant_can__replayed_counter_rejected_unless_repeats_tolerated)
{
    const auto thr = tanker();
    CanDrive d(kMain, thr[kMain], DriveConfig{}); // max_repeat 0
    const hf_can_frame_t f0 = thrust_frame(kMain, 500e3, 0.0, 7);
    ASSERT_EQ(d.on_command(f0, 0.0), HF_CAN_OK);
    EXPECT_EQ(d.on_command(f0, 0.1), HF_CAN_E_REPEAT); // the same frame again: replay
    EXPECT_EQ(d.on_command(thrust_frame(kMain, 900e3, 0.0, 7), 0.2), HF_CAN_E_REPEAT);
    EXPECT_EQ(rej(d, Reject::Repeat), 2u);
    EXPECT_NEAR(thrust_of(d.output(0.2, kNoHb), 6.7e5), 500e3, 1.0); // last valid kept
    EXPECT_EQ(d.on_command(thrust_frame(kMain, 600e3, 0.0, 8), 0.3), HF_CAN_OK);

    DriveConfig tol;
    tol.max_repeat = 1;
    CanDrive r(kMain, thr[kMain], tol);
    ASSERT_EQ(r.on_command(f0, 0.0), HF_CAN_OK);
    EXPECT_EQ(r.on_command(f0, 0.1), HF_CAN_OK);       // one repeat tolerated
    EXPECT_EQ(r.on_command(f0, 0.2), HF_CAN_E_REPEAT); // not two
    EXPECT_EQ(rej(r, Reject::Repeat), 1u);
    EXPECT_EQ(r.counters().accepted, 2u);
}

TEST(PlantCan, test_plant_can__skipped_counter_beyond_tolerance_rejected)
{
    const auto thr = tanker();
    for (uint8_t max_lost : {0, 1, 3, 14}) {
        DriveConfig dc;
        dc.max_lost = max_lost;
        CanDrive d(kMain, thr[kMain], dc);
        uint8_t c = 0;
        ASSERT_EQ(d.on_command(thrust_frame(kMain, 100e3, 0.0, c), 0.0), HF_CAN_OK);
        // a step of max_lost + 1 (max_lost frames lost) is accepted and the loss counted
        c = static_cast<uint8_t>((c + max_lost + 1) % 16);
        ASSERT_EQ(d.on_command(thrust_frame(kMain, 200e3, 0.0, c), 0.1), HF_CAN_OK)
            << "max_lost " << int(max_lost);
        EXPECT_EQ(d.counters().lost, max_lost);
        if (max_lost == 14) {
            continue; // a step of 16 is a repeat (docs/can.md)
        }
        // one more is refused, the set point stays
        const uint8_t jump = static_cast<uint8_t>((c + max_lost + 2) % 16);
        EXPECT_EQ(d.on_command(thrust_frame(kMain, 900e3, 0.0, jump), 0.2), HF_CAN_E_SEQUENCE);
        EXPECT_EQ(rej(d, Reject::Sequence), 1u);
        EXPECT_NEAR(thrust_of(d.output(0.2, kNoHb), 6.7e5), 200e3, 1.0);
    }
}

TEST(PlantCan, test_plant_can__one_stray_frame_costs_no_genuine_frame_and_a_restart_resyncs)
{
    const auto thr = tanker();
    CanDrive d(kMain, thr[kMain], DriveConfig{});
    std::vector<hf_can_frame_t> sent;
    for (uint8_t c = 0; c < 6; ++c) {
        sent.push_back(thrust_frame(kMain, 100e3 * (c + 1), 0.0, c));
        ASSERT_EQ(d.on_command(sent.back(), 0.1 * c), HF_CAN_OK);
    }
    // a replay of the frame with counter 2 (captured earlier): refused as a jump ...
    EXPECT_EQ(d.on_command(sent[2], 0.6), HF_CAN_E_SEQUENCE);
    EXPECT_NEAR(thrust_of(d.output(0.6, kNoHb), 6.7e5), 600e3, 1.0);
    // ... and the genuine next frame (counter 6) is accepted: nothing genuine lost
    EXPECT_EQ(d.on_command(thrust_frame(kMain, 700e3, 0.0, 6), 0.7), HF_CAN_OK);
    EXPECT_EQ(d.counters().rejected_total(), 1u);
    EXPECT_EQ(d.counters().lost, 0u);
    // a sender that restarted its counter at 0 (jump from 6): the first refused, then it runs
    EXPECT_EQ(d.on_command(thrust_frame(kMain, 50e3, 0.0, 0), 0.8), HF_CAN_E_SEQUENCE);
    EXPECT_EQ(d.on_command(thrust_frame(kMain, 60e3, 0.0, 1), 0.9), HF_CAN_OK);
    EXPECT_EQ(d.on_command(thrust_frame(kMain, 70e3, 0.0, 2), 1.0), HF_CAN_OK);
    EXPECT_NEAR(thrust_of(d.output(1.0, kNoHb), 6.7e5), 70e3, 1.0);
    EXPECT_EQ(rej(d, Reject::Sequence), 2u);
}

TEST(PlantCan, test_plant_can__out_of_range_and_beyond_rating_rejected)
{
    const auto thr = tanker();
    CanDrive d(kMain, thr[kMain], DriveConfig{});
    uint8_t c = 0;
    ASSERT_EQ(d.on_command(thrust_frame(kMain, 500e3, 0.0, c++), 0.0), HF_CAN_OK);
    // beyond the rating: 1.5 MN ahead, 0.9 MN astern, +1 % margin + 0.25 N
    EXPECT_EQ(d.on_command(thrust_frame(kMain, 1.6e6, 0.0, c++), 0.1), HF_CAN_E_RANGE);
    EXPECT_EQ(d.on_command(thrust_frame(kMain, -1.0e6, 0.0, c++), 0.1), HF_CAN_E_RANGE);
    EXPECT_EQ(d.on_command(thrust_frame(kMain, 1.5e6 * 1.01 + 1.0, 0.0, c++), 0.1), HF_CAN_E_RANGE);
    // the rudder sector +-35 deg (+0.01 rad margin)
    EXPECT_EQ(d.on_command(thrust_frame(kMain, 100e3, 40.0 * kDeg, c++), 0.1), HF_CAN_E_RANGE);
    EXPECT_EQ(d.on_command(thrust_frame(kMain, 100e3, -36.0 * kDeg, c++), 0.1), HF_CAN_E_RANGE);
    // the speed that gives the rating: sqrt(1.5e6 / 6.7e5) = 1.496 rev/s
    EXPECT_EQ(d.on_command(speed_frame(kMain, 1.6, c++), 0.1), HF_CAN_E_RANGE);
    EXPECT_EQ(rej(d, Reject::Limit), 6u);
    EXPECT_NEAR(thrust_of(d.output(0.1, kNoHb), 6.7e5), 500e3, 1.0);
    // a limit refusal used its counter value: the next +1 is accepted, no loss counted
    EXPECT_EQ(d.on_command(thrust_frame(kMain, 1.5e6, 35.0 * kDeg, c++), 0.2), HF_CAN_OK);
    EXPECT_EQ(d.on_command(thrust_frame(kMain, -0.9e6, -35.3 * kDeg, c++), 0.3), HF_CAN_OK);
    EXPECT_EQ(d.on_command(speed_frame(kMain, std::sqrt(1.5e6 / 6.7e5), c++), 0.4), HF_CAN_OK);
    EXPECT_EQ(d.counters().lost, 0u);

    // raw values outside the DBC: SpMode 2 (reserved) and an angle beyond +-3.1416 rad
    hf_can_frame_t f = thrust_frame(kMain, 100e3, 0.0, c);
    f.data[5] = static_cast<uint8_t>((f.data[5] & ~0x06u) | (2u << 1)); // SpMode bits 41-42
    reseal(f);
    EXPECT_EQ(d.on_command(f, 0.5), HF_CAN_E_RANGE);
    f = thrust_frame(kMain, 100e3, 0.0, c);
    f.data[3] = 0x00; // AngleSp raw 0x0000 = -3.2768 rad (valid from -3.1416)
    f.data[4] = 0x00;
    reseal(f);
    EXPECT_EQ(d.on_command(f, 0.5), HF_CAN_E_RANGE);
    EXPECT_EQ(rej(d, Reject::Range), 2u);
    EXPECT_NEAR(d.output(0.5, kNoHb).shaft_rps, std::sqrt(1.5e6 / 6.7e5), 1e-5);

    // the bow azimuth does not reverse (0 N astern): -10 kN is beyond 1 % of 350 kN
    CanDrive a(kBowAzi, thr[kBowAzi], DriveConfig{});
    EXPECT_EQ(a.on_command(thrust_frame(kBowAzi, -10e3, 170.0 * kDeg, 0), 0.0), HF_CAN_E_RANGE);
    EXPECT_EQ(a.on_command(thrust_frame(kBowAzi, -3e3, 179.0 * kDeg, 1), 0.0), HF_CAN_OK);
    // a full-rotation azimuth takes any angle; a tunnel thruster's angle is not checked
    CanDrive t(kBowTunnel, thr[kBowTunnel], DriveConfig{});
    EXPECT_EQ(t.on_command(thrust_frame(kBowTunnel, -300e3, 1.0, 0), 0.0), HF_CAN_OK);
    EXPECT_EQ(t.on_command(thrust_frame(kBowTunnel, 310e3, 0.0, 1), 0.0), HF_CAN_E_RANGE);
}

TEST(PlantCan, test_plant_can__invalid_set_point_stops_the_drive_and_reports_bad_command)
{
    const auto thr = tanker();
    CanDrive d(kMain, thr[kMain], DriveConfig{});
    ASSERT_EQ(d.on_command(thrust_frame(kMain, 500e3, 0.2, 0), 0.0), HF_CAN_OK);
    ASSERT_EQ(d.on_command(thrust_frame(kMain, kNaN, 0.2, 1), 0.1), HF_CAN_OK);
    EXPECT_EQ(d.output(0.1, kNoHb).shaft_rps, 0.0);
    EXPECT_EQ(d.counters().invalid_sp, 1u);
    EXPECT_TRUE(d.fault_bits(hfplant::ThrusterFeedback{}, false) & HF_CAN_FAULT_BAD_COMMAND);
    ASSERT_EQ(d.on_command(thrust_frame(kMain, 200e3, kNaN, 2), 0.2), HF_CAN_OK);
    EXPECT_TRUE(std::isnan(d.output(0.2, kNoHb).angle_rad)); // Invalid angle = hold
    EXPECT_FALSE(d.fault_bits(hfplant::ThrusterFeedback{}, false) & HF_CAN_FAULT_BAD_COMMAND);
}

// The documented ramp: no valid command for watchdog_s, then the thrust set point falls
// linearly at rating / ramp_time_s: T(t) = T0 - rate (t - t_last - watchdog_s), zero at
// t_last + watchdog_s + |T0| / rate. Checked at the analytic instants, ahead and astern.
TEST(PlantCan, test_plant_can__watchdog_ramp_reaches_zero_at_the_documented_time_and_rate)
{
    const auto thr = tanker();
    DriveConfig dc;
    dc.watchdog_s = 1.5;
    dc.ramp_time_s = 2.0;
    struct Case {
        uint8_t i;
        double thrust_N, rating_N, k;
    };
    for (const Case cs : {Case{kMain, 750e3, 1.5e6, 6.7e5}, Case{kMain, -600e3, 1.5e6, 6.7e5},
                          Case{kBowTunnel, -300e3, 300e3, 2.45e4}}) {
        CanDrive d(cs.i, thr[cs.i], dc);
        const double t_last = 10.0;
        ASSERT_EQ(d.on_command(thrust_frame(cs.i, cs.thrust_N, 0.3, 0), t_last), HF_CAN_OK);
        const double rate = cs.rating_N / dc.ramp_time_s; // N/s
        const double t0 = t_last + dc.watchdog_s;
        const double t_zero = t0 + std::fabs(cs.thrust_N) / rate;
        // held until the watchdog time
        for (double t = t_last; t < t0 - 1e-9; t += 0.05) {
            EXPECT_NEAR(thrust_of(d.output(t, kNoHb), cs.k), cs.thrust_N, 1.0);
            EXPECT_FALSE(d.timed_out());
        }
        // on the ramp: the analytic line at every 10 ms
        for (double t = t0; t <= t_zero + 0.5; t += 0.01) {
            const double want =
                std::copysign(std::max(0.0, std::fabs(cs.thrust_N) - rate * (t - t0)), cs.thrust_N);
            const hfplant::ThrusterCommand o = d.output(t, kNoHb);
            EXPECT_NEAR(thrust_of(o, cs.k), want, 1.0) << "t " << t;
            EXPECT_NEAR(o.angle_rad, 0.3, 1e-4); // angle held
            EXPECT_TRUE(d.timed_out());
        }
        EXPECT_NEAR(d.ramp().zero_at_s(), t_zero, 1e-9);
        EXPECT_EQ(d.output(t_zero + 1e-6, kNoHb).shaft_rps, 0.0);
        EXPECT_LE(t_zero - t0, dc.ramp_time_s + 1e-12); // never longer than the ramp time
        EXPECT_EQ(d.counters().watchdog_trips, 1u);
        EXPECT_TRUE(d.fault_bits(hfplant::ThrusterFeedback{}, false) & HF_CAN_FAULT_NO_COMMAND);
    }
}

TEST(PlantCan, test_plant_can__valid_command_after_the_watchdog_resumes)
{
    const auto thr = tanker();
    DriveConfig dc;
    dc.watchdog_s = 1.0;
    CanDrive d(kMain, thr[kMain], dc);
    ASSERT_EQ(d.on_command(thrust_frame(kMain, 900e3, 0.0, 3), 0.0), HF_CAN_OK);
    (void)d.output(0.5, kNoHb);
    (void)d.output(1.2, kNoHb); // ramping
    EXPECT_TRUE(d.timed_out());
    // a restarted controller: any counter starts a new sequence after the timeout
    ASSERT_EQ(d.on_command(thrust_frame(kMain, 400e3, 0.1, 11), 5.0), HF_CAN_OK);
    const hfplant::ThrusterCommand o = d.output(5.0, kNoHb);
    EXPECT_FALSE(d.timed_out());
    EXPECT_NEAR(thrust_of(o, 6.7e5), 400e3, 1.0);
    EXPECT_EQ(d.counters().resumes, 1u);
    EXPECT_FALSE(d.fault_bits(hfplant::ThrusterFeedback{}, false) & HF_CAN_FAULT_NO_COMMAND);
    ASSERT_EQ(d.on_command(thrust_frame(kMain, 410e3, 0.1, 12), 5.1), HF_CAN_OK);
    EXPECT_EQ(d.counters().rejected_total(), 0u);
}

TEST(PlantCan, test_plant_can__after_a_silence_the_first_frame_with_a_good_crc_resyncs)
{
    // lockstep drains frames without output() between them: the resync must not depend on
    // the ramp having been started
    const auto thr = tanker();
    DriveConfig dc;
    dc.watchdog_s = 1.0;
    CanDrive d(kMain, thr[kMain], dc);
    ASSERT_EQ(d.on_command(thrust_frame(kMain, 900e3, 0.0, 3), 0.0), HF_CAN_OK);
    ASSERT_EQ(d.on_command(thrust_frame(kMain, 900e3, 0.0, 4), 0.5), HF_CAN_OK);
    // within the watchdog a jump is refused (no resync)
    EXPECT_EQ(d.on_command(thrust_frame(kMain, 100e3, 0.0, 12), 0.9), HF_CAN_E_SEQUENCE);
    EXPECT_EQ(d.counters().resyncs, 0u);
    // 1.0 s after the last valid command (0.5 s): silent for the watchdog time
    hf_can_frame_t bad = thrust_frame(kMain, 200e3, 0.0, 9);
    bad.data[HF_CAN_CRC_BYTE] ^= 0x04u;
    EXPECT_EQ(d.on_command(bad, 1.5), HF_CAN_E_CRC); // a bad CRC never resynchronises
    EXPECT_EQ(d.on_command(thrust_frame(kMain, 200e3, 0.0, 4), 1.6), HF_CAN_E_REPEAT); // replay
    EXPECT_EQ(d.counters().resyncs, 0u);
    EXPECT_EQ(rej(d, Reject::Crc), 1u);
    EXPECT_EQ(rej(d, Reject::Repeat), 1u);
    // the controller back with its counter 5 ahead: accepted at once, the new reference
    ASSERT_EQ(d.on_command(thrust_frame(kMain, 300e3, 0.0, 9), 1.7), HF_CAN_OK);
    EXPECT_EQ(d.counters().resyncs, 1u);
    EXPECT_NEAR(thrust_of(d.output(1.7, kNoHb), 6.7e5), 300e3, 1.0);
    ASSERT_EQ(d.on_command(thrust_frame(kMain, 310e3, 0.0, 10), 1.8), HF_CAN_OK);
    EXPECT_EQ(d.on_command(thrust_frame(kMain, 310e3, 0.0, 15), 1.9), HF_CAN_E_SEQUENCE);
    EXPECT_EQ(d.counters().resyncs, 1u);
    EXPECT_EQ(d.counters().accepted, 4u);
    // the heartbeat likewise: back after its timeout with a jump, accepted on its first frame
    dc.heartbeat_timeout_s = 0.5;
    CanDriveBus bus(thr, dc);
    const auto n = static_cast<uint8_t>(thr.size());
    bus.receive(heartbeat(n, 0), 0.0);
    bus.receive(heartbeat(n, 1), 0.1);
    bus.receive(heartbeat(n, 9), 0.3); // a jump within the timeout: refused
    EXPECT_EQ(bus.counters().hb_accepted, 2u);
    bus.receive(heartbeat(n, 1), 0.7);         // its last accepted frame replayed after the timeout
    EXPECT_EQ(bus.counters().hb_accepted, 2u); // refused
    bus.receive(heartbeat(n, 7), 0.8);         // back: resynchronised
    EXPECT_EQ(bus.counters().hb_accepted, 3u);
    bus.receive(heartbeat(n, 8), 0.9);
    EXPECT_EQ(bus.counters().hb_accepted, 4u);
    bus.receive(heartbeat(n, 14), 1.0); // a jump, no silence: refused
    EXPECT_EQ(bus.counters().hb_accepted, 4u);
    EXPECT_EQ(bus.counters().hb_rejected[static_cast<std::size_t>(Reject::Sequence)], 3u);
}

TEST(PlantCan, test_plant_can__heartbeat_loss_ramps_once_a_heartbeat_was_seen)
{
    const auto thr = tanker();
    DriveConfig dc;
    dc.watchdog_s = 1.5;
    dc.heartbeat_timeout_s = 0.5;
    dc.ramp_time_s = 1.0;
    CanDriveBus bus(thr, dc);
    std::vector<hfplant::ThrusterCommand> out(thr.size());
    uint8_t c = 0;
    // commands alone: no heartbeat required before the first one
    for (int k = 0; k < 20; ++k, c = hf_can_counter_next(c)) {
        bus.receive(thrust_frame(kMain, 750e3, 0.0, c), 0.1 * k);
        bus.outputs(0.1 * k, out.data());
    }
    EXPECT_FALSE(bus.drive(kMain).timed_out());
    // heartbeats from t = 2.0 to 2.4, commands continue: at 2.4 + 0.5 the ramp starts
    uint8_t hc = 0;
    for (int k = 20; k < 60; ++k, c = hf_can_counter_next(c)) {
        const double t = 0.1 * k;
        if (k <= 24) {
            bus.receive(heartbeat(static_cast<uint8_t>(thr.size()), hc), t);
            hc = hf_can_counter_next(hc);
        }
        bus.receive(thrust_frame(kMain, 750e3, 0.0, c), t);
        bus.outputs(t, out.data());
        const double want = t < 2.9 - 1e-9 ? 750e3 : std::max(0.0, 750e3 - 1.5e6 * (t - 2.9));
        EXPECT_NEAR(thrust_of(out[kMain], 6.7e5), want, 1.0) << "t " << t;
    }
    EXPECT_TRUE(bus.heartbeat_lost(5.9));
    EXPECT_EQ(bus.counters().hb_accepted, 5u);
    EXPECT_EQ(bus.counters().hb_timeouts, 1u);
    // HEARTBEAT_LOST in the drive status
    std::vector<hfplant::ThrusterFeedback> fb(thr.size());
    std::vector<hf_can_frame_t> frames;
    bus.transmit(5.9, fb.data(), 0, frames);
    int statuses = 0;
    for (const hf_can_frame_t &f : frames) {
        hf_can_drv_status_t s{};
        if (hf_can_unpack_drv_status(&f, &s) == HF_CAN_OK) {
            EXPECT_TRUE(s.drive_faults & HF_CAN_DRVF_HEARTBEAT_LOST);
            statuses++;
        }
    }
    EXPECT_EQ(statuses, static_cast<int>(thr.size()));
    // the heartbeat back (a new sequence after the loss): the commands apply again
    bus.receive(heartbeat(static_cast<uint8_t>(thr.size()), 9), 6.0);
    bus.receive(thrust_frame(kMain, 300e3, 0.0, c), 6.0);
    bus.outputs(6.0, out.data());
    EXPECT_NEAR(thrust_of(out[kMain], 6.7e5), 300e3, 1.0);
    EXPECT_EQ(bus.drive(kMain).counters().resumes, 1u);
    // a heartbeat naming another thruster count is not one
    bus.receive(heartbeat(4, 10), 6.1);
    EXPECT_EQ(bus.counters().hb_mismatch, 1u);
}

TEST(PlantCan, test_plant_can__feedback_frames_decode_with_the_codec)
{
    const auto thr = tanker();
    hfplant::Plant plant = hfplant::Plant::load(
        std::string(HF_SOURCE_DIR) + "/config/vessels/shuttle_tanker.toml", hfplant::Environment{});
    CanDriveBus bus(thr, DriveConfig{});
    // run every thruster at a set point through the bus for a while, then compare feedback
    std::vector<hfplant::ThrusterCommand> cmd(thr.size());
    const double sp[6] = {150e3, -200e3, 300e3, -150e3, 100e3, 800e3};
    const double ang[6] = {0.0, 0.0, 1.0, -2.5, 0.0, 0.3};
    std::vector<hf_can_frame_t> frames;
    std::vector<hfplant::ThrusterFeedback> fb(thr.size());
    for (int k = 0; k < 40; ++k) {
        const double t = 0.5 * k;
        for (uint8_t i = 0; i < thr.size(); ++i) {
            bus.receive(thrust_frame(i, sp[i], ang[i], static_cast<uint8_t>(k % 16)), t);
        }
        bus.outputs(t, cmd.data());
        plant.set_thruster_commands(cmd.data(), cmd.size());
        plant.step(0.5);
        for (std::size_t i = 0; i < thr.size(); ++i) {
            fb[i] = plant.thruster_feedback(i);
        }
        frames.clear();
        bus.transmit(t + 0.5, fb.data(), 0, frames);
        std::size_t n_fb = 0;
        for (const hf_can_frame_t &f : frames) {
            uint8_t i = 0;
            const hf_can_kind_t kind = hf_can_frame_kind(f.id, &i);
            if (kind != HF_CAN_KIND_THR_FB) {
                ASSERT_EQ(kind, HF_CAN_KIND_DRV_STATUS);
                continue;
            }
            hf_can_thr_fb_t m{};
            ASSERT_EQ(hf_can_unpack_thr_fb(&f, &m), HF_CAN_OK); // length, CRC, ranges
            EXPECT_EQ(m.counter, k % 16);                       // +1 mod 16 per identifier
            EXPECT_EQ(m.thruster, i);
            // within half a wire step (4 N, 0.5 rpm, 0.0016 rad)
            EXPECT_NEAR(m.thrust_N, fb[i].thrust_N, 2.0 + 1e-7 * std::fabs(fb[i].thrust_N));
            EXPECT_NEAR(static_cast<double>(m.speed_rps) * 60.0, fb[i].shaft_rps * 60.0,
                        0.25 + 1e-5);
            EXPECT_NEAR(m.angle_rad, fb[i].angle_rad, 0.0008 + 1e-6);
            EXPECT_EQ(m.faults, 0) << "healthy thruster " << int(i);
            n_fb++;
        }
        EXPECT_EQ(n_fb, thr.size());
    }
    // after 20 s the main propeller delivers thrust (shaft limit 6 rpm/s): the frames say so
    EXPECT_GT(fb[kMain].thrust_N, 100e3);
    EXPECT_EQ(bus.drive(kMain).counters().fb_sent, 40u);
}

TEST(PlantCan, test_plant_can__injected_faults_show_in_the_feedback_bits)
{
    const auto thr = tanker();
    hfplant::Plant plant = hfplant::Plant::load(
        std::string(HF_SOURCE_DIR) + "/config/vessels/shuttle_tanker.toml", hfplant::Environment{});
    CanDriveBus bus(thr, DriveConfig{});
    plant.inject_failure(1, hfplant::FailureMode::Stop);
    plant.inject_failure(5, hfplant::FailureMode::StuckAngle, 0.2);
    plant.inject_failure(4, hfplant::FailureMode::FeedbackLost);
    const uint32_t power_lost = 1u << 3;
    // thruster 0 gets a command beyond its rating (BAD_COMMAND), the others valid ones
    bus.receive(thrust_frame(0, 400e3, 0.0, 0), 0.0);
    for (uint8_t i = 1; i < thr.size(); ++i) {
        bus.receive(thrust_frame(i, 50e3, 0.0, 0), 0.0);
    }
    std::vector<hfplant::ThrusterCommand> cmd(thr.size());
    bus.outputs(0.0, cmd.data());
    plant.set_thruster_commands(cmd.data(), cmd.size());
    plant.step(0.5);
    std::vector<hfplant::ThrusterFeedback> fb(thr.size());
    for (std::size_t i = 0; i < thr.size(); ++i) {
        fb[i] = plant.thruster_feedback(i);
    }
    std::vector<hf_can_frame_t> frames;
    bus.transmit(0.5, fb.data(), power_lost, frames);
    int want_fb[6] = {HF_CAN_FAULT_BAD_COMMAND | HF_CAN_FAULT_NO_COMMAND, // never a valid one
                      HF_CAN_FAULT_FAILED,
                      0,
                      HF_CAN_FAULT_POWER_LOST,
                      -1,
                      HF_CAN_FAULT_ANGLE_STUCK};
    int seen_fb[6] = {-1, -1, -1, -1, -1, -1};
    int state[6] = {-1, -1, -1, -1, -1, -1};
    for (const hf_can_frame_t &f : frames) {
        uint8_t i = 0;
        if (hf_can_frame_kind(f.id, &i) == HF_CAN_KIND_THR_FB) {
            hf_can_thr_fb_t m{};
            ASSERT_EQ(hf_can_unpack_thr_fb(&f, &m), HF_CAN_OK);
            seen_fb[i] = m.faults;
        } else {
            hf_can_drv_status_t s{};
            ASSERT_EQ(hf_can_unpack_drv_status(&f, &s), HF_CAN_OK);
            state[i] = s.state;
            EXPECT_EQ(s.faults, want_fb[i]);
            if (i == 3) {
                EXPECT_EQ(s.dc_link_V, 0.0F);
                EXPECT_TRUE(s.drive_faults & HF_CAN_DRVF_DC_UNDERVOLTAGE);
            }
            if (i == 0) {
                EXPECT_TRUE(s.drive_faults & HF_CAN_DRVF_E2E);
                EXPECT_EQ(s.rx_errors, 1);
            }
        }
    }
    for (int i = 0; i < 6; ++i) {
        EXPECT_EQ(seen_fb[i], want_fb[i]) << "thruster " << i; // 4: silent (-1)
    }
    EXPECT_EQ(state[1], HF_CAN_DRV_TRIPPED);
    EXPECT_EQ(state[3], HF_CAN_DRV_OFF);
    EXPECT_EQ(state[2], HF_CAN_DRV_RUNNING);
    EXPECT_EQ(state[0], HF_CAN_DRV_READY);
    EXPECT_EQ(state[4], -1); // feedback lost: no status either
    EXPECT_EQ(bus.drive(4).counters().fb_sent, 0u);
}

TEST(PlantCan, test_plant_can__status_once_per_period_e2e_flag_cleared_after_it)
{
    const auto thr = tanker();
    CanDriveBus bus(thr, DriveConfig{}); // status_period_s 1
    std::vector<hfplant::ThrusterFeedback> fb(thr.size());
    std::vector<hf_can_frame_t> frames;
    hf_can_frame_t bad = thrust_frame(kMain, 1e5, 0.0, 0);
    bad.data[0] ^= 0x80;
    bus.receive(bad, 0.0);
    std::vector<int> e2e;
    int n_status = 0;
    for (int k = 0; k <= 6; ++k) { // t = 0, 0.5, ..., 3.0: statuses at 0, 1, 2, 3
        frames.clear();
        bus.transmit(0.5 * k, fb.data(), 0, frames);
        for (const hf_can_frame_t &f : frames) {
            uint8_t i = 0;
            hf_can_drv_status_t s{};
            if (hf_can_frame_kind(f.id, &i) == HF_CAN_KIND_DRV_STATUS && i == kMain) {
                ASSERT_EQ(hf_can_unpack_drv_status(&f, &s), HF_CAN_OK);
                EXPECT_EQ(s.counter, n_status % 16);
                e2e.push_back(s.drive_faults & HF_CAN_DRVF_E2E ? 1 : 0);
                EXPECT_EQ(s.rx_errors, 1);
                n_status++;
            }
        }
    }
    EXPECT_EQ(n_status, 4);
    EXPECT_EQ(e2e, (std::vector<int>{1, 0, 0, 0}));
}

TEST(PlantCan, test_plant_can__corrupted_frames_never_accepted_random)
{
    // 5000 genuine frames with random set points; about a third corrupted by one or two
    // distinct flipped bits anywhere in the 8 bytes (CRC-8/SAE-J1850 finds every 1- and 2-bit
    // error in a frame, docs/can.md). Every corrupted frame is refused, every genuine one
    // accepted, and the drive's output always equals the last genuine frame's set point.
    const auto thr = tanker();
    CanDrive d(kMain, thr[kMain], DriveConfig{});
    std::mt19937_64 rng(12345);
    std::uniform_real_distribution<double> thrust(-0.9e6, 1.5e6), angle(-0.6, 0.6);
    uint8_t c = 0;
    double last_N = 0.0;
    uint64_t corrupted = 0;
    for (int k = 0; k < 5000; ++k) {
        const double t = 0.1 * k;
        const double sp = thrust(rng);
        hf_can_frame_t f = thrust_frame(kMain, sp, angle(rng), c);
        const unsigned pick = static_cast<unsigned>(rng() % 6); // 0: one bit, 1: two, else none
        if (pick <= 1) {
            corrupted++;
            const unsigned b1 = static_cast<unsigned>(rng() % 64);
            const unsigned b2 = (b1 + 1 + static_cast<unsigned>(rng() % 63)) % 64; // != b1
            f.data[b1 / 8] = static_cast<uint8_t>(f.data[b1 / 8] ^ (1u << (b1 % 8)));
            if (pick == 1) {
                f.data[b2 / 8] = static_cast<uint8_t>(f.data[b2 / 8] ^ (1u << (b2 % 8)));
            }
            EXPECT_EQ(d.on_command(f, t), HF_CAN_E_CRC) << "frame " << k;
        } else {
            ASSERT_EQ(d.on_command(f, t), HF_CAN_OK) << "genuine frame " << k;
            hf_can_thr_cmd_t m{};
            ASSERT_EQ(hf_can_unpack_thr_cmd(&f, &m), HF_CAN_OK);
            last_N = m.thrust_N;
            c = hf_can_counter_next(c);
        }
        EXPECT_NEAR(thrust_of(d.output(t, kNoHb), 6.7e5), last_N, 1e-6 * 1.5e6);
    }
    EXPECT_GT(corrupted, 1000u);
    EXPECT_EQ(rej(d, Reject::Crc), corrupted);
    EXPECT_EQ(d.counters().rejected_total(), corrupted);
    EXPECT_EQ(d.counters().accepted, 5000u - corrupted);
    std::printf("corrupted %llu of 5000 frames: %llu refused (crc), %llu accepted\n",
                static_cast<unsigned long long>(corrupted),
                static_cast<unsigned long long>(rej(d, Reject::Crc)),
                static_cast<unsigned long long>(d.counters().accepted));
}

TEST(PlantCan, test_plant_can__bad_configuration_refused)
{
    const auto thr = tanker();
    DriveConfig dc;
    EXPECT_EQ(hfapp::check_drive_config(dc), "");
    dc.watchdog_s = 0.0;
    EXPECT_NE(hfapp::check_drive_config(dc), "");
    EXPECT_THROW(CanDriveBus(thr, dc), std::invalid_argument);
    dc = DriveConfig{};
    dc.ramp_time_s = kNaN;
    EXPECT_NE(hfapp::check_drive_config(dc), "");
    dc = DriveConfig{};
    dc.max_lost = 15;
    EXPECT_NE(hfapp::check_drive_config(dc), "");
    dc = DriveConfig{};
    dc.heartbeat_timeout_s = -1.0;
    EXPECT_NE(hfapp::check_drive_config(dc), "");
    dc = DriveConfig{};
    std::vector<hfplant::ThrusterConfig> many(17, thr[0]);
    EXPECT_THROW(CanDriveBus(many, dc), std::invalid_argument);
    // a frame for a thruster the vessel does not have, and a feedback identifier: not commands
    CanDriveBus bus(thr, dc);
    bus.receive(thrust_frame(9, 1e3, 0.0, 0), 0.0);
    hf_can_frame_t fb = thrust_frame(0, 1e3, 0.0, 0);
    fb.id = HF_CAN_ID_THR_FB;
    bus.receive(fb, 0.0);
    EXPECT_EQ(bus.counters().no_drive, 1u);
    EXPECT_EQ(bus.counters().foreign, 1u);
    EXPECT_EQ(bus.counters().frames, 2u);
}
