// hf-plant run loop. One iteration per measurement period T (scenario meas_period_s):
//   apply due faults -> measure -> publish measurement (+ mission until the first command)
//   -> ground truth to LCM and CSV -> get the command (lockstep: wait for the reply with the
//   same seq; real time: latest received; open loop: scenario script) -> advance the plant by
//   T (real time: in steps of dt_s paced by the wall clock) -> publish thruster feedback.
#include "runner.hpp"

#include "hfplant/plant.hpp"
#include "hfplant/vessel_data.hpp"

#include "hf_math.h"

#include <holdfast/fault_injection_t.hpp>
#include <holdfast/ground_truth_t.hpp>
#include <holdfast/measurement_t.hpp>
#include <holdfast/setpoint_t.hpp>
#include <holdfast/thruster_command_t.hpp>
#include <holdfast/thruster_feedback_t.hpp>
#include <holdfast/waypoints_t.hpp>
#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cerrno>
#include <cstdarg>
#include <cmath>
#include <csignal>
#include <cstring>
#include <ctime>
#include <limits>
#include <poll.h>
#include <stdexcept>
#include <string>
#include <vector>

namespace hfapp
{

// The scenario's enums, the plant's fault bits and the LCM constants are one set of numbers.
using FI = holdfast::fault_injection_t;
using FB = holdfast::thruster_feedback_t;
static_assert(static_cast<int>(FaultAction::Fail) == FI::ACTION_FAIL &&
                  static_cast<int>(FaultAction::Recover) == FI::ACTION_RECOVER &&
                  static_cast<int>(FaultAction::StickAngle) == FI::ACTION_STICK_ANGLE &&
                  static_cast<int>(FaultAction::Derate) == FI::ACTION_DERATE &&
                  static_cast<int>(FaultAction::SensorDropout) == FI::ACTION_SENSOR_DROPOUT &&
                  static_cast<int>(FaultAction::StuckCommand) == FI::ACTION_STUCK_COMMAND &&
                  static_cast<int>(FaultAction::FeedbackLost) == FI::ACTION_FEEDBACK_LOST,
              "FaultAction != fault_injection_t ACTION_*");
static_assert(static_cast<int>(Sensor::Pos) == FI::SENSOR_POS &&
                  static_cast<int>(Sensor::Heading) == FI::SENSOR_HEADING &&
                  static_cast<int>(Sensor::Vel) == FI::SENSOR_VEL &&
                  static_cast<int>(Sensor::YawRate) == FI::SENSOR_YAW_RATE &&
                  static_cast<int>(Sensor::Depth) == FI::SENSOR_DEPTH &&
                  static_cast<int>(Sensor::Wind) == FI::SENSOR_WIND,
              "Sensor != fault_injection_t SENSOR_*");
static_assert(hfplant::HF_PLANT_FAULT_FAILED == static_cast<int>(FB::FAULT_FAILED) &&
                  hfplant::HF_PLANT_FAULT_ANGLE_STUCK == static_cast<int>(FB::FAULT_ANGLE_STUCK) &&
                  hfplant::HF_PLANT_FAULT_SATURATED == static_cast<int>(FB::FAULT_SATURATED) &&
                  hfplant::HF_PLANT_FAULT_BAD_COMMAND == static_cast<int>(FB::FAULT_BAD_COMMAND) &&
                  hfplant::HF_PLANT_FAULT_FEEDBACK_LOST ==
                      static_cast<int>(FB::FAULT_FEEDBACK_LOST),
              "plant fault bits != thruster_feedback_t FAULT_*");
static_assert(kMaxThrusters == FB::MAX_THRUSTERS && kMaxThrusters == HF_MAX_THRUSTERS &&
                  kMaxWaypoints == holdfast::waypoints_t::MAX_WAYPOINTS,
              "capacities differ");

namespace
{

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_signal(int)
{
    g_stop = 1;
}

double mono_s()
{
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

int64_t wall_us()
{
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

// Distance from point p to the polyline w (at least 2 points).
double polyline_distance(const std::vector<Waypoint> &w, double n, double e)
{
    double best = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i + 1 < w.size(); ++i) {
        const double an = w[i].north_m, ae = w[i].east_m;
        const double dn = w[i + 1].north_m - an, de = w[i + 1].east_m - ae;
        const double len2 = dn * dn + de * de;
        double s = len2 > 0.0 ? ((n - an) * dn + (e - ae) * de) / len2 : 0.0;
        s = std::min(1.0, std::max(0.0, s));
        best = std::min(best, std::hypot(n - (an + s * dn), e - (ae + s * de)));
    }
    return best;
}

// Shaft speed (rev/s, signed) giving `thrust_N` at bollard pull: thrust = k n|n| (vessel
// file). NaN stays NaN (the plant refuses it and counts a bad set point).
double shaft_rps(double thrust_N, double k_N_s2)
{
    return std::copysign(std::sqrt(std::fabs(thrust_N) / k_N_s2), thrust_N);
}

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

hfplant::Environment plant_env(const Scenario &sc)
{
    hfplant::Environment e;
    e.current_speed_m_s = sc.env.current.speed_m_s;
    e.current_from_rad = sc.env.current.from_rad;
    e.wind_speed_m_s = sc.env.wind.speed_m_s;
    e.wind_from_rad = sc.env.wind.from_rad;
    e.hs_m = sc.env.waves.hs_m;
    e.tp_s = sc.env.waves.tp_s;
    e.gamma = sc.env.waves.gamma;
    e.wave_from_rad = sc.env.waves.from_rad;
    e.wave_components = sc.env.waves.components;
    e.wave_seed = sc.seed;
    e.first_order = sc.env.waves.first_order;
    e.second_order = sc.env.waves.second_order == "full"     ? hfplant::SecondOrder::Full
                     : sc.env.waves.second_order == "newman" ? hfplant::SecondOrder::Newman
                                                             : hfplant::SecondOrder::None;
    return e;
}

} // namespace

std::string csv_header(unsigned n)
{
    std::string h = "t_s,x_m,y_m,psi_rad,u_m_s,v_m_s,r_rad_s,z_m,cp_x_m,cp_y_m,cp_err_m,"
                    "X_wind_N,Y_wind_N,N_wind_Nm,X_current_N,Y_current_N,N_current_Nm,"
                    "X_wave2_N,Y_wave2_N,N_wave2_Nm,X_thrust_N,Y_thrust_N,N_thrust_Nm,"
                    "wf_surge_m,wf_sway_m,wf_yaw_rad";
    for (const char *q : {"thrust_N", "angle_rad", "rpm", "faults"}) {
        for (unsigned i = 0; i < n; ++i) {
            h += ",thr" + std::to_string(i) + "_" + q;
        }
    }
    return h;
}

class RunnerImpl
{
  public:
    RunnerImpl(const Scenario &sc, const Options &opt)
        : sc_(sc), opt_(opt), plant_(make_plant(sc)), n_(plant_.thruster_count()), lcm_(opt.lcm_url)
    {
        if (n_ != sc.vessel.n_thrusters || n_ > static_cast<size_t>(kMaxThrusters)) {
            throw std::runtime_error("plant and vessel file disagree on the thruster count");
        }
        if (!lcm_.good()) {
            throw std::runtime_error("cannot open LCM at '" + opt.lcm_url +
                                     "' (for udpm: is there a multicast route? "
                                     "see docs/lcm.md)");
        }
        // subscribeFunction, not the member-function subscribe(): the latter's pointer-to-member
        // call in lcm-cpp-impl.hpp trips UBSan's vptr check (false positive, host-asan preset).
        lcm_.subscribeFunction(kChanCmd, &RunnerImpl::command_cb, this);
        lcm_.subscribeFunction(kChanFault, &RunnerImpl::fault_cb, this);
        if (!opt.csv.empty()) {
            csv_ = std::fopen(opt.csv.c_str(), "w");
            if (!csv_) {
                throw std::runtime_error("cannot write CSV '" + opt.csv +
                                         "': " + std::strerror(errno));
            }
            std::fprintf(csv_, "%s\n", csv_header(static_cast<unsigned>(n_)).c_str());
        }
        faults_ = sc.failures;
        for (size_t i = 0; i < n_; ++i) {
            cmd_[i] = hfplant::ThrusterCommand{0.0, 0.0, true};
        }
        period_ = sc.meas_period_s;
        dt_ = sc.dt_s;
        duration_ = opt.duration_s > 0.0 ? opt.duration_s : sc.duration_s;
        timeout_ = opt.reply_timeout_s > 0.0 ? opt.reply_timeout_s : sc.reply_timeout_s;
    }

    ~RunnerImpl()
    {
        if (csv_) {
            std::fclose(csv_);
        }
    }

    RunStats run()
    {
        g_stop = 0;
        std::signal(SIGINT, on_signal);
        std::signal(SIGTERM, on_signal);
        const double wall0 = mono_s();
        const auto n_meas = static_cast<int64_t>(std::llround(duration_ / period_));
        const auto substeps = static_cast<int64_t>(std::llround(period_ / dt_));
        for (int64_t k = 0; k <= n_meas; ++k) {
            seq_ = k;
            const double t = static_cast<double>(k) * period_;
            apply_due_faults(t);
            publish_measurement(t);
            record_truth(t);
            if (k == n_meas || g_stop) {
                break;
            }
            if (opt_.open_loop) {
                scripted_command(t);
            } else if (opt_.lockstep) {
                if (!wait_reply()) {
                    break; // controller gone: kMaxConsecutiveMissed timeouts in a row
                }
            }
            if (opt_.lockstep) {
                apply_command();
                plant_.step(period_);
            } else {
                advance_real_time(wall0, k, substeps);
            }
            publish_feedback();
            if (g_stop) {
                break;
            }
        }
        st_.interrupted = g_stop != 0;
        st_.sim_s = plant_.state().time_s;
        st_.wall_s = mono_s() - wall0;
        for (size_t i = 0; i < n_; ++i) {
            st_.bad_commands += plant_.thruster_feedback(i).bad_commands;
        }
        if (err_count_ > 0) {
            st_.cp_err_mean_m = err_sum_ / static_cast<double>(err_count_);
            const double var =
                err_sum2_ / static_cast<double>(err_count_) - st_.cp_err_mean_m * st_.cp_err_mean_m;
            st_.cp_err_std_m = std::sqrt(std::max(0.0, var));
        }
        std::signal(SIGINT, SIG_DFL);
        std::signal(SIGTERM, SIG_DFL);
        return st_;
    }

  private:
    static hfplant::Plant make_plant(const Scenario &sc)
    {
        hfplant::Options po;
        po.internal_dt_s = sc.dt_s;
        po.sensor_seed = sc.seed + 1;
        po.sensor_noise = sc.sensor_noise;
        try {
            hfplant::Plant p = hfplant::Plant::load(sc.vessel_path, plant_env(sc), po);
            hfplant::State s;
            s.x_m = sc.initial_pose[0];
            s.y_m = sc.initial_pose[1];
            s.z_m = sc.initial_depth_m;
            s.psi_rad = hf_wrap_pi(sc.initial_pose[2]);
            s.u_m_s = sc.initial_vel[0];
            s.v_m_s = sc.initial_vel[1];
            s.r_rad_s = sc.initial_vel[2];
            p.set_state(s);
            return p;
        } catch (const hfplant::Error &e) {
            throw std::runtime_error(sc.path + ": plant: " + e.what());
        }
    }

    __attribute__((format(printf, 2, 3))) void note(const char *fmt, ...)
    {
        if (opt_.quiet) {
            return;
        }
        va_list ap;
        va_start(ap, fmt);
        std::fputs("hf-plant: ", stderr);
        std::vfprintf(stderr, fmt, ap);
        std::fputc('\n', stderr);
        va_end(ap);
    }

    // ---- faults ---------------------------------------------------------------------------
    void apply_due_faults(double t)
    {
        // the schedule and LCM faults share one list, applied in time order
        std::stable_sort(faults_.begin() + static_cast<std::ptrdiff_t>(next_fault_), faults_.end(),
                         [](const Fault &a, const Fault &b) { return a.at_s < b.at_s; });
        while (next_fault_ < faults_.size() && faults_[next_fault_].at_s <= t + 1e-9) {
            apply_fault(faults_[next_fault_++], t);
        }
    }

    void apply_fault(const Fault &f, double t)
    {
        st_.faults_applied++;
        const bool sensor = f.sensor != Sensor::None;
        std::string what;
        if (sensor) {
            plant_.set_sensor_dropout(plant_channel(f.sensor),
                                      f.action == FaultAction::SensorDropout);
            what = "sensor " + std::to_string(static_cast<int>(f.sensor));
        } else {
            for (size_t i = 0; i < n_; ++i) {
                if (!(f.thruster_mask & (1u << i))) {
                    continue;
                }
                if (f.action == FaultAction::Recover) {
                    plant_.clear_failure(i);
                } else {
                    plant_.inject_failure(i, plant_mode(f.action), f.value);
                }
                what +=
                    (what.empty() ? "thruster id " : ",") + std::to_string(sc_.vessel.thr[i].id);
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
        note("t=%.3f s: fault %s %s (%s)", t, fault_action_name(f.action), what.c_str(),
             f.line ? ("scenario line " + std::to_string(f.line)).c_str() : "LCM");
    }

    static void fault_cb(const lcm::ReceiveBuffer *, const std::string &,
                         const holdfast::fault_injection_t *m, RunnerImpl *self)
    {
        self->on_fault(m);
    }

    void on_fault(const holdfast::fault_injection_t *m)
    {
        Fault f;
        f.at_s = std::max(0.0, static_cast<double>(m->at_sim_time_us) * 1e-6);
        f.value = m->value;
        f.sensor = static_cast<Sensor>(m->sensor);
        const int a = m->action;
        const bool action_ok = a >= static_cast<int>(FaultAction::Fail) &&
                               a <= static_cast<int>(FaultAction::FeedbackLost);
        // sensor actions (dropout, or recover of a sensor) name a sensor; thruster actions none
        const bool sensor_in_range = m->sensor >= FI::SENSOR_NONE && m->sensor <= FI::SENSOR_WIND;
        const bool sensor_ok =
            sensor_in_range && (a == FI::ACTION_SENSOR_DROPOUT
                                    ? m->sensor != FI::SENSOR_NONE
                                    : a == FI::ACTION_RECOVER || m->sensor == FI::SENSOR_NONE);
        f.action = static_cast<FaultAction>(action_ok ? a : 1);
        const uint32_t all = n_ >= 32 ? 0xffffffffu : ((1u << n_) - 1u);
        if (f.sensor == Sensor::None) {
            if (m->power_group >= 0) {
                f.power_group = m->power_group;
                for (size_t i = 0; i < n_; ++i) {
                    if (sc_.vessel.thr[i].power_group == m->power_group) {
                        f.thruster_mask |= 1u << i;
                    }
                }
            } else {
                f.thruster_mask = static_cast<uint32_t>(m->thruster_mask);
            }
        }
        const bool value_ok = f.action != FaultAction::Derate ||
                              (std::isfinite(f.value) && f.value >= 0.0 && f.value <= 1.0);
        const bool mask_ok =
            f.sensor != Sensor::None || (f.thruster_mask != 0 && (f.thruster_mask & ~all) == 0);
        if (!action_ok || !sensor_ok || !value_ok || !mask_ok) {
            st_.faults_rejected++;
            std::fprintf(stderr,
                         "hf-plant: %s: rejected fault_injection_t (action %d, mask 0x%x, "
                         "power_group %d, sensor %d, value %g)\n",
                         kChanFault, a, static_cast<unsigned>(m->thruster_mask), m->power_group,
                         m->sensor, m->value);
            return;
        }
        faults_.push_back(f);
    }

    // ---- measurement, mission, truth, feedback ------------------------------------------
    void publish_measurement(double t)
    {
        const hfplant::Measurement m = plant_.measure();
        holdfast::measurement_t out{};
        out.timestamp_us = wall_us();
        out.sim_time_us = std::llround(t * 1e6);
        out.seq = seq_;
        out.pos_ned_m[0] = m.north_m;
        out.pos_ned_m[1] = m.east_m;
        out.heading_rad = m.heading_rad;
        out.vel_body_m_s[0] = m.u_m_s;
        out.vel_body_m_s[1] = m.v_m_s;
        out.yaw_rate_rad_s = m.yaw_rate_rad_s;
        out.depth_m = m.depth_m;
        out.wind_speed_m_s = m.wind_speed_m_s;
        out.wind_from_body_rad = m.wind_from_body_rad;
        using M = holdfast::measurement_t;
        out.valid = (m.pos_valid ? M::VALID_POS : 0) | (m.heading_valid ? M::VALID_HEADING : 0) |
                    (m.vel_valid ? M::VALID_VEL : 0) | (m.yaw_rate_valid ? M::VALID_YAW_RATE : 0) |
                    (m.depth_valid ? M::VALID_DEPTH : 0) | (m.wind_valid ? M::VALID_WIND : 0);
        // the plant samples every channel but position at the heading rate (plant.hpp)
        out.fresh = (m.pos_fresh ? M::VALID_POS : 0) |
                    (m.heading_fresh ? M::VALID_HEADING | M::VALID_VEL | M::VALID_YAW_RATE |
                                           M::VALID_DEPTH | M::VALID_WIND
                                     : 0);
        if (st_.cmds_used == 0 && !opt_.open_loop) {
            publish_mission(); // until the controller has answered once
        }
        lcm_.publish(kChanMeas, &out);
        st_.measurements++;
        meas_pub_wall_ = mono_s();
    }

    void publish_mission()
    {
        if (sc_.mode == Mode::Dp) {
            holdfast::setpoint_t sp{};
            sp.timestamp_us = wall_us();
            sp.mode = holdfast::setpoint_t::MODE_DP;
            sp.pos_ned_m[0] = sc_.setpoint_ned_m[0];
            sp.pos_ned_m[1] = sc_.setpoint_ned_m[1];
            sp.heading_rad = hf_wrap_pi(sc_.setpoint_heading_rad);
            sp.depth_m = sc_.vessel.depth.enabled ? sc_.setpoint_depth_m : kNaN;
            sp.max_speed[0] = sp.max_speed[1] = sp.max_speed[2] = kNaN;
            lcm_.publish(kChanSetpoint, &sp);
            return;
        }
        holdfast::waypoints_t w{};
        w.timestamp_us = wall_us();
        w.n_waypoints = static_cast<int32_t>(sc_.waypoints.size());
        w.start_index = 0;
        for (size_t i = 0; i < static_cast<size_t>(holdfast::waypoints_t::MAX_WAYPOINTS); ++i) {
            const bool used = i < sc_.waypoints.size();
            w.north_m[i] = used ? sc_.waypoints[i].north_m : 0.0;
            w.east_m[i] = used ? sc_.waypoints[i].east_m : 0.0;
            w.heading_rad[i] = used ? hf_wrap_pi(sc_.waypoints[i].heading_rad) : 0.0;
            w.depth_m[i] = used && sc_.vessel.depth.enabled ? sc_.track_depth_m : kNaN;
            w.speed_m_s[i] = used && sc_.track_speed_m_s > 0.0 ? sc_.track_speed_m_s : kNaN;
        }
        w.accept_radius_m = sc_.accept_radius_m;
        lcm_.publish(kChanWaypoints, &w);
        holdfast::setpoint_t sp{};
        sp.timestamp_us = wall_us();
        sp.mode = holdfast::setpoint_t::MODE_TRACK;
        sp.pos_ned_m[0] = sp.pos_ned_m[1] = sp.heading_rad = sp.depth_m = kNaN;
        sp.max_speed[0] = sp.max_speed[1] = sp.max_speed[2] = kNaN;
        lcm_.publish(kChanSetpoint, &sp);
    }

    void record_truth(double t)
    {
        const hfplant::State s = plant_.state();
        const hfplant::Loads ld = plant_.loads();
        const hfplant::WaveMotion wm = plant_.wave_motion();
        const auto cp =
            plant_.point_ned(sc_.vessel.control_point_m[0], sc_.vessel.control_point_m[1]);
        const double err = sc_.mode == Mode::Dp ? std::hypot(cp[0] - sc_.setpoint_ned_m[0],
                                                             cp[1] - sc_.setpoint_ned_m[1])
                                                : polyline_distance(sc_.waypoints, cp[0], cp[1]);
        st_.cp_err_max_m = std::max(st_.cp_err_max_m, err);
        err_sum_ += err;
        err_sum2_ += err * err;
        err_count_++;

        holdfast::ground_truth_t g{};
        g.timestamp_us = wall_us();
        g.sim_time_us = std::llround(t * 1e6);
        g.seq = seq_;
        g.pose[0] = s.x_m;
        g.pose[1] = s.y_m;
        g.pose[2] = s.psi_rad;
        g.vel[0] = s.u_m_s;
        g.vel[1] = s.v_m_s;
        g.vel[2] = s.r_rad_s;
        g.depth_m = s.z_m;
        g.control_point_ned_m[0] = cp[0];
        g.control_point_ned_m[1] = cp[1];
        // Force4 is [X, Y, Z, N]; the message carries the horizontal [X, Y, N]
        const int dof[3] = {0, 1, 3};
        for (int j = 0; j < 3; ++j) {
            g.tau_wind[j] = ld.wind[static_cast<size_t>(dof[j])];
            g.tau_current[j] = ld.current[static_cast<size_t>(dof[j])];
            g.tau_wave[j] = ld.wave2[static_cast<size_t>(dof[j])];
            g.tau_thrust[j] = ld.thrust[static_cast<size_t>(dof[j])];
        }
        g.wave_elevation_m = wm.elevation_m;
        g.n_thrusters = static_cast<int32_t>(n_);
        int32_t flags[kMaxThrusters] = {};
        for (size_t i = 0; i < n_; ++i) {
            const hfplant::ThrusterFeedback fb = plant_.thruster_feedback(i);
            g.thrust_N[i] = fb.true_thrust_N;
            g.angle_rad[i] = fb.true_angle_rad;
            g.rpm[i] = fb.true_shaft_rps * 60.0;
            flags[i] = fault_flags(i, fb);
        }
        lcm_.publish(kChanTruth, &g);
        if (!csv_) {
            return;
        }
        std::fprintf(csv_, "%.3f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g", t, s.x_m,
                     s.y_m, s.psi_rad, s.u_m_s, s.v_m_s, s.r_rad_s, s.z_m, cp[0], cp[1], err);
        for (const double *v : {g.tau_wind, g.tau_current, g.tau_wave, g.tau_thrust}) {
            std::fprintf(csv_, ",%.6g,%.6g,%.6g", v[0], v[1], v[2]);
        }
        std::fprintf(csv_, ",%.9g,%.9g,%.9g", wm.surge_m, wm.sway_m, wm.yaw_rad);
        for (const double *v : {g.thrust_N, g.angle_rad, g.rpm}) {
            for (size_t i = 0; i < n_; ++i) {
                std::fprintf(csv_, ",%.6g", v[i]);
            }
        }
        for (size_t i = 0; i < n_; ++i) {
            std::fprintf(csv_, ",%d", flags[i]);
        }
        std::fputc('\n', csv_);
    }

    int32_t fault_flags(size_t i, const hfplant::ThrusterFeedback &fb) const
    {
        int32_t f = fb.fault_flags;
        if (power_lost_ & (1u << i)) {
            f |= FB::FAULT_POWER_LOST;
        }
        if (no_command_) {
            f |= FB::FAULT_NO_COMMAND;
        }
        return f;
    }

    void publish_feedback()
    {
        holdfast::thruster_feedback_t fbm{};
        fbm.timestamp_us = wall_us();
        fbm.sim_time_us = std::llround(plant_.state().time_s * 1e6);
        fbm.n_thrusters = static_cast<int32_t>(n_);
        for (size_t i = 0; i < n_; ++i) {
            const hfplant::ThrusterFeedback fb = plant_.thruster_feedback(i);
            fbm.rpm[i] = fb.shaft_rps * 60.0;
            fbm.angle_rad[i] = fb.angle_rad;
            fbm.thrust_N[i] = fb.thrust_N;
            fbm.fault_flags[i] = fault_flags(i, fb);
        }
        lcm_.publish(kChanFeedback, &fbm);
    }

    // ---- commands -------------------------------------------------------------------------
    // thruster_command_t -> plant set points: rpm when finite, else thrust_N through
    // thrust = k n|n|; both non-finite -> NaN speed, which the plant refuses and counts.
    void take_command(const holdfast::thruster_command_t &m)
    {
        for (size_t i = 0; i < n_; ++i) {
            const hf_thruster_cfg_t &th = sc_.vessel.thr[i];
            double rps = kNaN;
            if (std::isfinite(m.rpm[i])) {
                rps = m.rpm[i] / 60.0;
            } else if (std::isfinite(m.thrust_N[i])) {
                rps = shaft_rps(m.thrust_N[i], th.k_thrust_N_s2);
            }
            cmd_[i].shaft_rps = rps;
            cmd_[i].angle_rad = m.angle_rad[i];
            cmd_[i].enabled = (m.enabled_mask >> i) & 1;
        }
        st_.cmds_used++;
        no_command_ = false;
        cmd_new_ = true;
    }

    static void command_cb(const lcm::ReceiveBuffer *, const std::string &,
                           const holdfast::thruster_command_t *m, RunnerImpl *self)
    {
        self->on_command(m);
    }

    void on_command(const holdfast::thruster_command_t *m)
    {
        st_.cmds_received++;
        if (m->n_thrusters != static_cast<int32_t>(n_)) {
            st_.bad_msgs++;
            if (st_.bad_msgs == 1) {
                std::fprintf(
                    stderr, "hf-plant: %s: command for %d thrusters, the vessel has %zu: ignored\n",
                    kChanCmd, m->n_thrusters, n_);
            }
            return;
        }
        if (opt_.open_loop) {
            return; // counted, never applied
        }
        if (m->seq >= 0 && m->seq < seq_) {
            st_.late++;
            if (opt_.lockstep) {
                return;
            }
        }
        if (opt_.lockstep) {
            if (m->seq != seq_) {
                st_.unmatched++;
                return;
            }
            got_reply_ = true;
        } else {
            got_any_ = true;
        }
        take_command(*m);
    }

    // Handle LCM traffic until `deadline` (monotonic s) or until stop() says so.
    template <class Done> void handle_until(double deadline, Done done)
    {
        const int fd = lcm_.getFileno();
        while (!done() && !g_stop) {
            const double left = deadline - mono_s();
            if (left <= 0.0) {
                break;
            }
            pollfd p{fd, POLLIN, 0};
            timespec ts{};
            ts.tv_sec = static_cast<time_t>(left);
            ts.tv_nsec = static_cast<long>((left - static_cast<double>(ts.tv_sec)) * 1e9);
            const int r = ppoll(&p, 1, &ts, nullptr);
            if (r > 0 && (p.revents & POLLIN)) {
                lcm_.handle();
            }
        }
    }

    bool wait_reply()
    {
        got_reply_ = false;
        handle_until(meas_pub_wall_ + timeout_, [this] { return got_reply_; });
        const double waited_ms = (mono_s() - meas_pub_wall_) * 1e3;
        st_.max_wait_ms = std::max(st_.max_wait_ms, waited_ms);
        if (got_reply_) {
            consecutive_missed_ = 0;
            return true;
        }
        if (g_stop) {
            return true;
        }
        st_.missed++;
        no_command_ = true;
        consecutive_missed_++;
        st_.max_consecutive_missed = std::max(st_.max_consecutive_missed, consecutive_missed_);
        if (st_.missed == 1 || consecutive_missed_ == kMaxConsecutiveMissed) {
            std::fprintf(stderr,
                         "hf-plant: lockstep: timeout: no %s answered measurement seq %lld "
                         "(sim t %.3f s) within %.3f s; holding the last command\n",
                         kChanCmd, static_cast<long long>(seq_),
                         static_cast<double>(seq_) * period_, timeout_);
        }
        if (consecutive_missed_ >= kMaxConsecutiveMissed) {
            std::fprintf(stderr,
                         "hf-plant: lockstep: %d consecutive timeouts: no controller is answering "
                         "on %s (LCM %s); stopping\n",
                         kMaxConsecutiveMissed, kChanCmd, opt_.lcm_url.c_str());
            st_.aborted_no_controller = true;
            return false;
        }
        return true;
    }

    void scripted_command(double t)
    {
        const ThrustStep *cur = nullptr;
        for (const ThrustStep &s : sc_.thrust_script) {
            if (s.at_s <= t + 1e-9) {
                cur = &s;
            }
        }
        for (size_t i = 0; i < n_; ++i) {
            const double thrust = cur ? cur->thrust_N[i] : 0.0;
            cmd_[i].shaft_rps = shaft_rps(thrust, sc_.vessel.thr[i].k_thrust_N_s2);
            cmd_[i].angle_rad = cur && !cur->angle_rad.empty() ? cur->angle_rad[i] : 0.0;
            cmd_[i].enabled = true;
        }
        cmd_new_ = true;
    }

    // Give the plant the command set points only when they changed: a held command is not
    // re-sent, so one NaN command counts as one bad set point, not one per period / sub-step.
    void apply_command()
    {
        if (cmd_new_) {
            plant_.set_thruster_commands(cmd_, n_);
            cmd_new_ = false;
        }
    }

    // Real time: sub-steps of dt paced by the monotonic clock; commands arriving meanwhile
    // apply from the next sub-step on.
    void advance_real_time(double wall0, int64_t k, int64_t substeps)
    {
        got_any_ = false;
        for (int64_t j = 0; j < substeps && !g_stop; ++j) {
            const double t_sub = static_cast<double>(k * substeps + j) * dt_;
            apply_due_faults(t_sub);
            apply_command();
            plant_.step(dt_);
            const double deadline = wall0 + static_cast<double>(k * substeps + j + 1) * dt_;
            handle_until(deadline, [] { return false; });
        }
        if (!opt_.open_loop && !got_any_) {
            st_.missed++;
            no_command_ = true;
            if (st_.missed == 1) {
                std::fprintf(stderr,
                             "hf-plant: real time: no %s during the %.3f s after measurement seq "
                             "%lld; holding the last command (further misses are counted)\n",
                             kChanCmd, period_, static_cast<long long>(seq_));
            }
        }
    }

    const Scenario &sc_;
    const Options &opt_;
    hfplant::Plant plant_;
    size_t n_;
    lcm::LCM lcm_;
    std::FILE *csv_ = nullptr;
    hfplant::ThrusterCommand cmd_[kMaxThrusters];
    std::vector<Fault> faults_;
    size_t next_fault_ = 0;
    uint32_t power_lost_ = 0;
    bool no_command_ = false;
    bool got_reply_ = false;
    bool got_any_ = false;
    bool cmd_new_ = true; // cmd_ not yet given to the plant
    int consecutive_missed_ = 0;
    int64_t seq_ = 0;
    double period_ = 0.5, dt_ = 0.05, duration_ = 0.0, timeout_ = 1.0;
    double meas_pub_wall_ = 0.0;
    double err_sum_ = 0.0, err_sum2_ = 0.0;
    uint64_t err_count_ = 0;
    RunStats st_;
};

Runner::Runner(const Scenario &sc, const Options &opt) : impl_(new RunnerImpl(sc, opt)) {}
Runner::~Runner() = default;
RunStats Runner::run()
{
    return impl_->run();
}

void print_summary(std::FILE *out, const Scenario &sc, const Options &opt, const RunStats &st)
{
    const char *mode =
        opt.open_loop ? (opt.lockstep ? "open-loop, as fast as possible" : "open-loop, real time")
                      : (opt.lockstep ? "lockstep" : "real time");
    std::fprintf(out, "hf-plant summary: scenario %s (%s)\n", sc.name.c_str(), sc.path.c_str());
    std::fprintf(out, "  mode              %s, LCM %s\n", mode, opt.lcm_url.c_str());
    std::fprintf(out, "  simulated         %.3f s in %.3f s wall (%.1fx real time)\n", st.sim_s,
                 st.wall_s, st.wall_s > 0.0 ? st.sim_s / st.wall_s : 0.0);
    std::fprintf(out, "  measurements      %llu\n",
                 static_cast<unsigned long long>(st.measurements));
    std::fprintf(
        out,
        "  commands          received %llu, used %llu, missed %llu (%s), late "
        "%llu, unmatched %llu, wrong size %llu\n",
        static_cast<unsigned long long>(st.cmds_received),
        static_cast<unsigned long long>(st.cmds_used), static_cast<unsigned long long>(st.missed),
        opt.lockstep ? "timeouts" : "periods without a command",
        static_cast<unsigned long long>(st.late), static_cast<unsigned long long>(st.unmatched),
        static_cast<unsigned long long>(st.bad_msgs));
    if (opt.lockstep && !opt.open_loop) {
        std::fprintf(out, "  reply wait        max %.3f ms; most consecutive timeouts %d\n",
                     st.max_wait_ms, st.max_consecutive_missed);
    }
    std::fprintf(out, "  bad set points    %llu (NaN/inf, refused by the plant)\n",
                 static_cast<unsigned long long>(st.bad_commands));
    std::fprintf(out, "  faults            applied %llu, rejected %llu\n",
                 static_cast<unsigned long long>(st.faults_applied),
                 static_cast<unsigned long long>(st.faults_rejected));
    std::fprintf(out, "  control point err %s: max %.3f m, mean %.3f m, std %.3f m\n",
                 sc.mode == Mode::Dp ? "(from set point)" : "(from track)", st.cp_err_max_m,
                 st.cp_err_mean_m, st.cp_err_std_m);
    if (st.aborted_no_controller) {
        std::fprintf(out, "  STOPPED: no controller answered (%d consecutive timeouts)\n",
                     kMaxConsecutiveMissed);
    }
    if (st.interrupted) {
        std::fprintf(out, "  INTERRUPTED by signal\n");
    }
}

int exit_code(const RunStats &st)
{
    if (st.interrupted) {
        return kExitInterrupted;
    }
    return st.aborted_no_controller ? kExitNoController : kExitOk;
}

} // namespace hfapp
