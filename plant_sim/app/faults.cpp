// hf-plant fault schedule: scenario failures and LCM fault injection -> plant failures.
#include "faults.hpp"

#include "hf_lcm_channels.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace hfapp
{

using FI = holdfast::fault_injection_t;

// The scenario's enums and the LCM constants are one set of numbers.
static_assert(static_cast<int>(FaultAction::Fail) == FI::ACTION_FAIL &&
                  static_cast<int>(FaultAction::Recover) == FI::ACTION_RECOVER &&
                  static_cast<int>(FaultAction::StickAngle) == FI::ACTION_STICK_ANGLE &&
                  static_cast<int>(FaultAction::Derate) == FI::ACTION_DERATE &&
                  static_cast<int>(FaultAction::SensorDropout) == FI::ACTION_SENSOR_DROPOUT &&
                  static_cast<int>(FaultAction::StuckCommand) == FI::ACTION_STUCK_COMMAND &&
                  static_cast<int>(FaultAction::FeedbackLost) == FI::ACTION_FEEDBACK_LOST &&
                  static_cast<int>(FaultAction::SensorFreeze) == FI::ACTION_SENSOR_FREEZE,
              "FaultAction != fault_injection_t ACTION_*");
static_assert(static_cast<int>(Sensor::Pos) == FI::SENSOR_POS &&
                  static_cast<int>(Sensor::Heading) == FI::SENSOR_HEADING &&
                  static_cast<int>(Sensor::Vel) == FI::SENSOR_VEL &&
                  static_cast<int>(Sensor::YawRate) == FI::SENSOR_YAW_RATE &&
                  static_cast<int>(Sensor::Depth) == FI::SENSOR_DEPTH &&
                  static_cast<int>(Sensor::Wind) == FI::SENSOR_WIND,
              "Sensor != fault_injection_t SENSOR_*");

namespace
{

hfplant::FailureMode plant_mode(FaultAction a)
{
    switch (a) {
    case FaultAction::Fail:
        return hfplant::FailureMode::Stop;
    case FaultAction::StickAngle:
        return hfplant::FailureMode::StuckAngle;
    case FaultAction::Derate:
        return hfplant::FailureMode::Derate;
    case FaultAction::StuckCommand:
        return hfplant::FailureMode::StuckCommand;
    case FaultAction::FeedbackLost:
        return hfplant::FailureMode::FeedbackLost;
    default:
        return hfplant::FailureMode::None;
    }
}

hfplant::SensorChannel plant_channel(Sensor s)
{
    switch (s) {
    case Sensor::Heading:
        return hfplant::SensorChannel::Heading;
    case Sensor::Vel:
        return hfplant::SensorChannel::Velocity;
    case Sensor::YawRate:
        return hfplant::SensorChannel::YawRate;
    case Sensor::Depth:
        return hfplant::SensorChannel::Depth;
    case Sensor::Wind:
        return hfplant::SensorChannel::Wind;
    default:
        return hfplant::SensorChannel::Position;
    }
}

} // namespace

FaultSchedule::FaultSchedule(const Scenario &sc, std::size_t n_thrusters, bool quiet)
    : sc_(sc), n_(n_thrusters), quiet_(quiet), faults_(sc.failures)
{
}

void FaultSchedule::apply_due(double t, hfplant::Plant &plant)
{
    // the schedule and LCM faults share one list, applied in time order
    std::stable_sort(faults_.begin() + static_cast<std::ptrdiff_t>(next_), faults_.end(),
                     [](const Fault &a, const Fault &b) { return a.at_s < b.at_s; });
    while (next_ < faults_.size() && faults_[next_].at_s <= t + 1e-9) {
        const Fault f = faults_[next_++];
        apply(f, t, plant);
    }
}

void FaultSchedule::apply(const Fault &f, double t, hfplant::Plant &plant)
{
    applied_++;
    const bool sensor = f.sensor != Sensor::None;
    std::string what;
    if (sensor) {
        // dropout and freeze are independent; recover clears both
        const hfplant::SensorChannel ch = plant_channel(f.sensor);
        if (f.action == FaultAction::SensorFreeze) {
            plant.set_sensor_freeze(ch, true);
        } else {
            plant.set_sensor_dropout(ch, f.action == FaultAction::SensorDropout);
            if (f.action == FaultAction::Recover) {
                plant.set_sensor_freeze(ch, false);
            }
        }
        what = "sensor " + std::to_string(static_cast<int>(f.sensor));
    } else {
        for (size_t i = 0; i < n_; ++i) {
            if (!(f.thruster_mask & (1u << i))) {
                continue;
            }
            if (f.action == FaultAction::Recover) {
                plant.clear_failure(i);
            } else {
                plant.inject_failure(i, plant_mode(f.action), f.value);
            }
            what +=
                (what.empty() ? "thruster id " : ",") + std::to_string(sc_.vessel.thrusters[i].id);
        }
        if (f.power_group >= 0) {
            if (f.action == FaultAction::Fail) {
                power_lost_ |= f.thruster_mask;
            } else if (f.action == FaultAction::Recover) {
                power_lost_ &= ~f.thruster_mask;
            }
            what += " (power group " + std::to_string(f.power_group) + ")";
        }
    }
    if (!quiet_) {
        const std::string src = f.line ? "scenario line " + std::to_string(f.line) : "LCM";
        (void)std::fprintf(stderr, "hf-plant: t=%.3f s: fault %s %s (%s)\n", t,
                           fault_action_name(f.action), what.c_str(), src.c_str());
    }
}

void FaultSchedule::add_from_lcm(const holdfast::fault_injection_t &m)
{
    Fault f;
    f.at_s = std::max(0.0, static_cast<double>(m.at_sim_time_us) * 1e-6);
    f.value = m.value;
    f.sensor = static_cast<Sensor>(m.sensor);
    // int8_t is a number here (an ACTION_* code), not a character
    const int a = m.action; // NOLINT(bugprone-signed-char-misuse,cert-str34-c)
    const bool action_ok = a >= static_cast<int>(FaultAction::Fail) &&
                           a <= static_cast<int>(FaultAction::SensorFreeze);
    // sensor actions (dropout, freeze, or recover of a sensor) name a sensor; thruster actions
    // none
    const bool sensor_in_range = m.sensor >= FI::SENSOR_NONE && m.sensor <= FI::SENSOR_WIND;
    const bool sensor_ok =
        sensor_in_range && (a == FI::ACTION_SENSOR_DROPOUT || a == FI::ACTION_SENSOR_FREEZE
                                ? m.sensor != FI::SENSOR_NONE
                                : a == FI::ACTION_RECOVER || m.sensor == FI::SENSOR_NONE);
    f.action = static_cast<FaultAction>(action_ok ? a : 1);
    const uint32_t all = n_ >= 32 ? 0xffffffffu : ((1u << n_) - 1u);
    if (f.sensor == Sensor::None) {
        if (m.power_group >= 0) {
            f.power_group = m.power_group;
            for (size_t i = 0; i < n_; ++i) {
                if (sc_.vessel.thrusters[i].power_group == m.power_group) {
                    f.thruster_mask |= 1u << i;
                }
            }
        } else {
            f.thruster_mask = static_cast<uint32_t>(m.thruster_mask);
        }
    }
    const bool value_ok = f.action != FaultAction::Derate ||
                          (std::isfinite(f.value) && f.value >= 0.0 && f.value <= 1.0);
    const bool mask_ok =
        f.sensor != Sensor::None || (f.thruster_mask != 0 && (f.thruster_mask & ~all) == 0);
    if (!action_ok || !sensor_ok || !value_ok || !mask_ok) {
        rejected_++;
        (void)std::fprintf(stderr,
                           "hf-plant: %s: rejected fault_injection_t (action %d, mask 0x%x, "
                           "power_group %d, sensor %d, value %g)\n",
                           HF_LCM_CHAN_FAULT, a, static_cast<unsigned>(m.thruster_mask),
                           m.power_group, m.sensor, m.value);
        return;
    }
    faults_.push_back(f);
}

} // namespace hfapp
