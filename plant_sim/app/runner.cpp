// hf-plant run loop. One iteration per measurement period T (scenario meas_period_s):
//   apply due faults -> measure -> publish measurement (+ mission until the first command;
//   --drop-meas: some not published) -> ground truth to LCM and CSV -> get the command
//   (lockstep: wait for the reply with the same seq; real time: latest received; open loop:
//   scenario script) -> advance the plant by T (real time: in steps of dt_s paced by the wall
//   clock) -> publish thruster feedback.
// With --can the thruster set points come from the emulated drives (can_drives.hpp): in
// lockstep the reply on HF_CMD is only the tick barrier, after it the CAN socket is drained
// (the controller writes its frames before publishing HF_CMD) and the period is stepped in
// dt_s sub-steps with the drives' outputs (watchdog ramps); in real time frames apply as they
// arrive. Feedback then goes out as CAN frames, not on HF_THR_FB.
#include "runner.hpp"

#include "can_drives.hpp"
#include "can_io.hpp"
#include "clock.hpp"
#include "faults.hpp"

#include "hfplant/angles.hpp"
#include "hfplant/plant.hpp"
#include "hfplant/vessel_data.hpp"

#include <holdfast/ground_truth_t.hpp>
#include <holdfast/thruster_feedback_t.hpp>
#include <holdfast/waypoints_t.hpp>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace hfapp
{

using FB = holdfast::thruster_feedback_t;
// The plant's fault bits and the LCM constants are one set of numbers.
static_assert(hfplant::HF_PLANT_FAULT_FAILED == static_cast<int>(FB::FAULT_FAILED) &&
                  hfplant::HF_PLANT_FAULT_ANGLE_STUCK == static_cast<int>(FB::FAULT_ANGLE_STUCK) &&
                  hfplant::HF_PLANT_FAULT_SATURATED == static_cast<int>(FB::FAULT_SATURATED) &&
                  hfplant::HF_PLANT_FAULT_BAD_COMMAND == static_cast<int>(FB::FAULT_BAD_COMMAND) &&
                  hfplant::HF_PLANT_FAULT_FEEDBACK_LOST ==
                      static_cast<int>(FB::FAULT_FEEDBACK_LOST),
              "plant fault bits != thruster_feedback_t FAULT_*");
static_assert(kMaxThrusters == FB::MAX_THRUSTERS &&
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

hfplant::Environment plant_env(const Scenario &sc)
{
    hfplant::Environment e;
    e.current_speed_m_s = sc.env.current.speed_m_s;
    e.current_from_rad = sc.env.current.from_rad;
    e.wind_speed_m_s = sc.env.wind.speed_m_s;
    e.wind_from_rad = sc.env.wind.from_rad;
    e.wind_gust.spectrum = hfplant::gust_spectrum_from_name(sc.env.wind.gust_spectrum);
    e.wind_gust.transverse_ratio = sc.env.wind.gust_transverse_ratio;
    e.wind_gust.components = sc.env.wind.gust_components;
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

// Drive configuration from the command line (docs/can-drives.md defaults).
DriveConfig drive_config(const Options &opt, double period_s)
{
    DriveConfig dc;
    dc.watchdog_s = opt.can_watchdog_s > 0.0 ? opt.can_watchdog_s : 3.0 * period_s;
    dc.heartbeat_timeout_s =
        opt.can_heartbeat_timeout_s >= 0.0 ? opt.can_heartbeat_timeout_s : dc.watchdog_s;
    dc.ramp_time_s = opt.ramp_time_s;
    dc.max_lost = static_cast<uint8_t>(opt.can_counter_tolerance);
    dc.max_repeat = static_cast<uint8_t>(opt.can_repeat_tolerance);
    return dc;
}

// The --drop-meas generator's seed: the scenario seed, decorrelated from the wave (seed) and
// sensor (seed + 1) streams.
constexpr uint64_t kDropSeedMix = 0x9E3779B97F4A7C15ull;

hfplant::Plant make_plant(const Scenario &sc)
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
        s.psi_rad = hfplant::wrap_pi(sc.initial_pose[2]);
        s.u_m_s = sc.initial_vel[0];
        s.v_m_s = sc.initial_vel[1];
        s.r_rad_s = sc.initial_vel[2];
        p.set_state(s);
        return p;
    } catch (const hfplant::Error &e) {
        throw std::runtime_error(sc.path + ": plant: " + e.what());
    }
}

} // namespace

class RunnerImpl
{
  public:
    RunnerImpl(const Scenario &sc, const Options &opt)
        : sc_(sc), opt_(opt), plant_(make_plant(sc)), n_(plant_.thruster_count()),
          faults_(sc, n_, opt.quiet), period_(sc.meas_period_s), dt_(sc.dt_s),
          duration_(opt.duration_s > 0.0 ? opt.duration_s : sc.duration_s),
          matcher_(opt, n_, period_,
                   opt.reply_timeout_s > 0.0 ? opt.reply_timeout_s : sc.reply_timeout_s),
          io_(
              opt.lcm_url,
              [this](const holdfast::thruster_command_t &m) {
                  if (matcher_.accept(m, seq_, st_)) {
                      take_command(m);
                  }
              },
              [this](const holdfast::fault_injection_t &m) { faults_.add_from_lcm(m); }),
          drop_rng_(sc.seed ^ kDropSeedMix)
    {
        if (n_ != sc.vessel.thrusters.size() || n_ > static_cast<size_t>(kMaxThrusters)) {
            throw std::runtime_error("plant and vessel file disagree on the thruster count");
        }
        for (size_t i = 0; i < n_; ++i) {
            ramps_.emplace_back(sc.vessel.thrusters[i], opt.ramp_time_s);
        }
        if (!opt.can_iface.empty()) {
            if (n_ > HF_CAN_MAX_THRUSTERS) {
                throw std::runtime_error("--can: at most 16 thrusters on one bus");
            }
            can_cfg_ = drive_config(opt, period_);
            can_ = std::make_unique<CanDriveBus>(sc.vessel.thrusters, can_cfg_);
            can_io_ = std::make_unique<CanIo>(opt.can_iface, n_, opt.can_fd);
            if (!opt.lockstep) { // in lockstep the socket is drained after the HF_CMD barrier
                io_.set_extra_fd([this] { return can_io_->fd(); },
                                 [this] { drain_can(can_now_s_); });
            }
        }
        if (!opt.csv.empty()) {
            csv_ = std::make_unique<CsvWriter>(opt.csv, static_cast<unsigned>(n_));
        }
        for (size_t i = 0; i < n_; ++i) {
            cmd_[i] = hfplant::ThrusterCommand{0.0, 0.0, true};
        }
    }

    RunStats run()
    {
        g_stop = 0;
        (void)std::signal(SIGINT, on_signal);
        (void)std::signal(SIGTERM, on_signal);
        const double wall0 = mono_s();
        const auto n_meas = static_cast<int64_t>(std::llround(duration_ / period_));
        const auto substeps = static_cast<int64_t>(std::llround(period_ / dt_));
        for (int64_t k = 0; k <= n_meas; ++k) {
            seq_ = k;
            const double t = static_cast<double>(k) * period_;
            faults_.apply_due(t, plant_);
            publish_measurement(t);
            record_truth(t);
            if (k == n_meas || g_stop) {
                break;
            }
            if (opt_.open_loop) {
                scripted_command(t);
            } else if (opt_.lockstep && !meas_dropped_) {
                if (!matcher_.wait_reply(io_, seq_, meas_pub_wall_, st_, no_command_, &g_stop)) {
                    break; // controller gone: --max-missed timeouts in a row
                }
            }
            if (opt_.lockstep && (can_ || opt_.cmd_timeout_s > 0.0)) {
                if (can_) {
                    drain_can(t); // the frames written before the HF_CMD barrier
                }
                for (int64_t j = 0; j < substeps && !g_stop; ++j) {
                    apply_setpoints(static_cast<double>(k * substeps + j) * dt_);
                    plant_.step(dt_);
                }
            } else if (opt_.lockstep) {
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
        st_.faults_applied = faults_.applied();
        st_.faults_rejected = faults_.rejected();
        for (size_t i = 0; i < n_; ++i) {
            st_.bad_commands += plant_.thruster_feedback(i).bad_commands;
        }
        if (err_count_ > 0) {
            st_.cp_err_mean_m = err_sum_ / static_cast<double>(err_count_);
            const double var =
                err_sum2_ / static_cast<double>(err_count_) - st_.cp_err_mean_m * st_.cp_err_mean_m;
            st_.cp_err_std_m = std::sqrt(std::max(0.0, var));
        }
        (void)std::signal(SIGINT, SIG_DFL);
        (void)std::signal(SIGTERM, SIG_DFL);
        return st_;
    }

  private:
    // ---- measurement, truth, feedback ---------------------------------------------------
    void publish_measurement(double t)
    {
        // measured even when dropped: the sensor noise stream does not depend on --drop-meas
        const holdfast::measurement_t out = to_measurement(plant_.measure(), t, seq_);
        if (st_.cmds_used == 0 && !opt_.open_loop) {
            io_.publish_mission(sc_); // until the controller has answered once
        }
        st_.measurements++;
        // one draw per measurement, uniform in [0, 1) from the top 53 bits (the same on every
        // platform, unlike std::uniform_real_distribution)
        const double u = static_cast<double>(drop_rng_() >> 11) * 0x1.0p-53;
        meas_dropped_ = u < opt_.drop_meas;
        if (meas_dropped_) {
            st_.meas_dropped++;
            return;
        }
        io_.publish(kChanMeas, out);
        meas_pub_wall_ = mono_s();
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
        io_.publish(kChanTruth, g);
        if (csv_) {
            csv_->row(t, s, cp, err, g, wm, flags);
        }
    }

    int32_t fault_flags(size_t i, const hfplant::ThrusterFeedback &fb) const
    {
        if (can_) { // what the drive reports, plus the plant's own FEEDBACK_LOST
            return static_cast<int32_t>(
                       can_->drive(i).fault_bits(fb, (faults_.power_lost_mask() >> i) & 1u)) |
                   (fb.fault_flags & FB::FAULT_FEEDBACK_LOST);
        }
        int32_t f = fb.fault_flags;
        if (faults_.power_lost_mask() & (1u << i)) {
            f |= FB::FAULT_POWER_LOST;
        }
        if (no_command_) {
            f |= FB::FAULT_NO_COMMAND;
        }
        return f;
    }

    void publish_feedback()
    {
        if (can_) {
            hfplant::ThrusterFeedback fb[kMaxThrusters];
            for (size_t i = 0; i < n_; ++i) {
                fb[i] = plant_.thruster_feedback(i);
            }
            tx_.clear();
            can_->transmit(plant_.state().time_s, fb, faults_.power_lost_mask(), tx_);
            can_io_->send(tx_);
            can_io_->maintain();
            return;
        }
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
        io_.publish(kChanFeedback, fbm);
    }

    // ---- commands -------------------------------------------------------------------------
    // thruster_command_t -> plant set points: rpm when finite, else thrust_N through
    // thrust = k n|n|; both non-finite -> NaN speed, which the plant refuses and counts.
    void take_command(const holdfast::thruster_command_t &m)
    {
        if (can_) { // the set points come over CAN; HF_CMD is the tick barrier
            st_.cmds_used++;
            no_command_ = false;
            return;
        }
        last_cmd_t_s_ = plant_.state().time_s;
        cmd_seen_ = true;
        if (cmd_timed_out_) {
            cmd_timed_out_ = false;
            st_.cmd_resumes++;
            if (!opt_.quiet) {
                (void)std::fprintf(stderr, "hf-plant: t=%.3f s: %s again: command timeout over\n",
                                   last_cmd_t_s_, kChanCmd);
            }
        }
        for (size_t i = 0; i < n_; ++i) {
            const hfplant::ThrusterConfig &th = sc_.vessel.thrusters[i];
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
            cmd_[i].shaft_rps = shaft_rps(thrust, sc_.vessel.thrusters[i].k_thrust_N_s2);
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

    // The set points of the sub-step starting at t: the CAN drives' outputs, the --cmd-timeout
    // ramp once no command came for cmd_timeout_s (after a first one), else the command.
    void apply_setpoints(double t)
    {
        if (can_) {
            can_->outputs(t, cmd_);
            plant_.set_thruster_commands(cmd_, n_);
            return;
        }
        if (opt_.cmd_timeout_s > 0.0 && cmd_seen_ && t >= last_cmd_t_s_ + opt_.cmd_timeout_s) {
            if (!cmd_timed_out_) {
                cmd_timed_out_ = true;
                st_.cmd_timeouts++;
                for (size_t i = 0; i < n_; ++i) {
                    ramps_[i].start(cmd_[i], last_cmd_t_s_ + opt_.cmd_timeout_s);
                }
                if (!opt_.quiet) {
                    (void)std::fprintf(stderr,
                                       "hf-plant: t=%.3f s: no %s for %.3f s: every thruster "
                                       "ramps to zero\n",
                                       t, kChanCmd, opt_.cmd_timeout_s);
                }
            }
            hfplant::ThrusterCommand r[kMaxThrusters];
            for (size_t i = 0; i < n_; ++i) {
                r[i] = ramps_[i].at(t);
            }
            plant_.set_thruster_commands(r, n_);
            cmd_new_ = true; // the held command applies again when a new one ends the ramp
            return;
        }
        apply_command();
    }

    void drain_can(double t)
    {
        can_io_->drain([this, t](const hf_can_frame_t &f) { can_->receive(f, t); });
    }

    // Real time: sub-steps of dt paced by the monotonic clock; commands arriving meanwhile
    // apply from the next sub-step on (CAN frames: at the time of the sub-step they arrive in).
    void advance_real_time(double wall0, int64_t k, int64_t substeps)
    {
        matcher_.start_period();
        for (int64_t j = 0; j < substeps && !g_stop; ++j) {
            const double t_sub = static_cast<double>(k * substeps + j) * dt_;
            faults_.apply_due(t_sub, plant_);
            apply_setpoints(t_sub);
            plant_.step(dt_);
            can_now_s_ = t_sub + dt_;
            const double deadline = wall0 + static_cast<double>(k * substeps + j + 1) * dt_;
            io_.handle_until(
                deadline, [] { return false; }, &g_stop);
        }
        if (!opt_.open_loop && !matcher_.got_any()) {
            st_.missed++;
            no_command_ = true;
            if (st_.missed == 1) {
                (void)std::fprintf(
                    stderr,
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
    FaultSchedule faults_;
    double period_ = 0.5, dt_ = 0.05, duration_ = 0.0;
    CommandMatcher matcher_;
    LcmIo io_;
    std::unique_ptr<CsvWriter> csv_;
    hfplant::ThrusterCommand cmd_[kMaxThrusters];
    bool no_command_ = false;
    bool cmd_new_ = true; // cmd_ not yet given to the plant
    int64_t seq_ = 0;
    double meas_pub_wall_ = 0.0;
    double err_sum_ = 0.0, err_sum2_ = 0.0;
    uint64_t err_count_ = 0;
    RunStats st_;
    // --drop-meas
    std::mt19937_64 drop_rng_;
    bool meas_dropped_ = false;
    // --cmd-timeout
    std::vector<RampToZero> ramps_;
    bool cmd_seen_ = false, cmd_timed_out_ = false;
    double last_cmd_t_s_ = 0.0;
    // --can
    DriveConfig can_cfg_;
    std::unique_ptr<CanDriveBus> can_;
    std::unique_ptr<CanIo> can_io_;
    double can_now_s_ = 0.0;
    std::vector<hf_can_frame_t> tx_;

  public:
    const CanDriveBus *can() const
    {
        return can_.get();
    }
    const CanIo *can_io() const
    {
        return can_io_.get();
    }
    const DriveConfig &can_config() const
    {
        return can_cfg_;
    }
};

Runner::Runner(const Scenario &sc, const Options &opt) : impl_(new RunnerImpl(sc, opt)) {}
Runner::~Runner() = default;
RunStats Runner::run()
{
    return impl_->run();
}
const CanDriveBus *Runner::can() const
{
    return impl_->can();
}
const CanIo *Runner::can_io() const
{
    return impl_->can_io();
}
const DriveConfig &Runner::can_config() const
{
    return impl_->can_config();
}

namespace
{
using ull = unsigned long long;

std::string reasons_text(const std::array<uint64_t, kRejectCount> &r)
{
    std::string s;
    for (std::size_t k = 0; k < kRejectCount; ++k) {
        s += (k ? " " : "") + std::string(reject_name(static_cast<Reject>(k))) + " " +
             std::to_string(r[k]);
    }
    return s;
}

uint64_t sum(const std::array<uint64_t, kRejectCount> &r)
{
    uint64_t s = 0;
    for (const uint64_t x : r) {
        s += x;
    }
    return s;
}

void print_can(std::FILE *out, const Scenario &sc, const Runner &rn)
{
    const CanDriveBus &bus = *rn.can();
    const DriveConfig &dc = rn.can_config();
    const hf_can_socket_counters_t &k = rn.can_io()->counters();
    const BusCounters &b = bus.counters();
    (void)std::fprintf(
        out,
        "  CAN               %s (%s): watchdog %.3f s, heartbeat timeout %.3f s%s, "
        "ramp %.3f s, counter tolerance %d lost / %d repeats\n",
        rn.can_io()->iface().c_str(), rn.can_io()->can_fd() ? "CAN FD, BRS" : "classic CAN",
        dc.watchdog_s, dc.heartbeat_timeout_s, dc.heartbeat_timeout_s > 0.0 ? "" : " (off)",
        dc.ramp_time_s, static_cast<int>(dc.max_lost), static_cast<int>(dc.max_repeat));
    (void)std::fprintf(out,
                       "  CAN bus           frames %llu (foreign %llu, no such drive %llu); "
                       "heartbeats %llu (refused %llu: %s; other thruster count %llu, losses "
                       "%llu)\n",
                       static_cast<ull>(b.frames), static_cast<ull>(b.foreign),
                       static_cast<ull>(b.no_drive), static_cast<ull>(b.hb_accepted),
                       static_cast<ull>(sum(b.hb_rejected)), reasons_text(b.hb_rejected).c_str(),
                       static_cast<ull>(b.hb_mismatch), static_cast<ull>(b.hb_timeouts));
    (void)std::fprintf(out,
                       "  CAN socket        tx %u (dropped %u, short %u, down %u, errors %u), rx "
                       "%u (FD %u; short %u, FD above 8 bytes %u, errors %u), error frames %u "
                       "(bus-off %u), down %u, reopened %u\n",
                       k.tx_frames, k.tx_dropped, k.tx_short, k.tx_down, k.tx_errors, k.rx_frames,
                       k.rx_fd, k.rx_short, k.rx_long, k.rx_errors, k.err_frames, k.err_bus_off,
                       k.down, k.reopens);
    for (std::size_t i = 0; i < bus.size(); ++i) {
        const DriveCounters &c = bus.drive(i).counters();
        (void)std::fprintf(out,
                           "  CAN drive %-2zu      accepted %llu, refused %llu (%s), invalid set "
                           "point %llu, lost %llu, watchdog %llu, resumed %llu, resynced %llu, "
                           "feedback %llu, status %llu  [%s]\n",
                           i, static_cast<ull>(c.accepted), static_cast<ull>(c.rejected_total()),
                           reasons_text(c.rejected).c_str(), static_cast<ull>(c.invalid_sp),
                           static_cast<ull>(c.lost), static_cast<ull>(c.watchdog_trips),
                           static_cast<ull>(c.resumes), static_cast<ull>(c.resyncs),
                           static_cast<ull>(c.fb_sent), static_cast<ull>(c.status_sent),
                           sc.vessel.thrusters[i].name.c_str());
    }
}

std::string json_str(const std::string &v)
{
    std::string o = "\"";
    for (const char ch : v) {
        const auto c = static_cast<unsigned char>(ch);
        if (c == '"' || c == '\\') {
            o += '\\';
            o += ch;
        } else if (c < 0x20) {
            char buf[8];
            (void)std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
            o += buf;
        } else {
            o += ch;
        }
    }
    return o + "\"";
}

std::string json_num(double v)
{
    if (!std::isfinite(v)) {
        return "null";
    }
    char buf[32];
    (void)std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

std::string json_reasons(const std::array<uint64_t, kRejectCount> &r)
{
    std::string s = "{";
    for (std::size_t k = 0; k < kRejectCount; ++k) {
        s += (k ? ", " : "") + json_str(reject_name(static_cast<Reject>(k))) + ": " +
             std::to_string(r[k]);
    }
    return s + "}";
}
} // namespace

bool write_summary_json(const std::string &path, const Scenario &sc, const Options &opt,
                        const RunStats &st, const Runner *runner, std::string &err)
{
    std::string j = "{\n";
    const auto kv = [&j](const char *k, const std::string &v, bool last = false) {
        j += std::string("  ") + json_str(k) + ": " + v + (last ? "\n" : ",\n");
    };
    const auto u = [](uint64_t v) { return std::to_string(v); };
    kv("format", json_str("holdfast.plant-summary/1"));
    kv("scenario", json_str(sc.name));
    kv("scenario_file", json_str(sc.path));
    kv("mode", json_str(opt.open_loop ? "open-loop" : opt.lockstep ? "lockstep" : "real time"));
    kv("sim_s", json_num(st.sim_s));
    kv("wall_s", json_num(st.wall_s));
    kv("measurements", u(st.measurements));
    kv("meas_dropped", u(st.meas_dropped));
    kv("drop_meas_fraction", json_num(opt.drop_meas));
    kv("commands_received", u(st.cmds_received));
    kv("commands_used", u(st.cmds_used));
    kv("missed", u(st.missed));
    kv("late", u(st.late));
    kv("unmatched", u(st.unmatched));
    kv("wrong_size", u(st.bad_msgs));
    kv("bad_set_points", u(st.bad_commands));
    kv("faults_applied", u(st.faults_applied));
    kv("faults_rejected", u(st.faults_rejected));
    kv("cmd_timeout_s", opt.cmd_timeout_s > 0.0 ? json_num(opt.cmd_timeout_s) : "null");
    kv("cmd_timeouts", u(st.cmd_timeouts));
    kv("cmd_resumes", u(st.cmd_resumes));
    kv("cp_err_max_m", json_num(st.cp_err_max_m));
    kv("cp_err_mean_m", json_num(st.cp_err_mean_m));
    kv("cp_err_std_m", json_num(st.cp_err_std_m));
    kv("stopped_no_controller", st.aborted_no_controller ? "true" : "false");
    const CanDriveBus *bus = runner ? runner->can() : nullptr;
    if (!bus) {
        kv("can", "null", true);
    } else {
        const DriveConfig &dc = runner->can_config();
        const BusCounters &b = bus->counters();
        const hf_can_socket_counters_t &k = runner->can_io()->counters();
        std::string c = "{\n";
        c += "    \"iface\": " + json_str(runner->can_io()->iface()) + ",\n";
        c += std::string("    \"fd\": ") + (runner->can_io()->can_fd() ? "true" : "false") + ",\n";
        c += "    \"watchdog_s\": " + json_num(dc.watchdog_s) + ",\n";
        c += "    \"heartbeat_timeout_s\": " + json_num(dc.heartbeat_timeout_s) + ",\n";
        c += "    \"ramp_time_s\": " + json_num(dc.ramp_time_s) + ",\n";
        c += "    \"counter_tolerance\": " + std::to_string(dc.max_lost) + ",\n";
        c += "    \"repeat_tolerance\": " + std::to_string(dc.max_repeat) + ",\n";
        c += "    \"bus\": {\"frames\": " + u(b.frames) + ", \"foreign\": " + u(b.foreign) +
             ", \"no_drive\": " + u(b.no_drive) + ", \"heartbeats\": " + u(b.hb_accepted) +
             ", \"heartbeat_refused\": " + json_reasons(b.hb_rejected) +
             ", \"heartbeat_other_count\": " + u(b.hb_mismatch) +
             ", \"heartbeat_losses\": " + u(b.hb_timeouts) + "},\n";
        c += "    \"socket\": {\"tx_frames\": " + u(k.tx_frames) +
             ", \"tx_dropped\": " + u(k.tx_dropped) + ", \"tx_short\": " + u(k.tx_short) +
             ", \"tx_down\": " + u(k.tx_down) + ", \"tx_errors\": " + u(k.tx_errors) +
             ", \"rx_frames\": " + u(k.rx_frames) + ", \"rx_fd\": " + u(k.rx_fd) +
             ", \"rx_long\": " + u(k.rx_long) + ", \"rx_short\": " + u(k.rx_short) +
             ", \"rx_errors\": " + u(k.rx_errors) + ", \"err_frames\": " + u(k.err_frames) +
             ", \"err_bus_off\": " + u(k.err_bus_off) + ", \"down\": " + u(k.down) +
             ", \"reopens\": " + u(k.reopens) + "},\n";
        c += "    \"drives\": [";
        for (std::size_t i = 0; i < bus->size(); ++i) {
            const DriveCounters &d = bus->drive(i).counters();
            c += std::string(i ? "," : "") + "\n      {\"index\": " + std::to_string(i) +
                 ", \"id\": " + std::to_string(sc.vessel.thrusters[i].id) +
                 ", \"name\": " + json_str(sc.vessel.thrusters[i].name) +
                 ", \"accepted\": " + u(d.accepted) + ", \"refused\": " + u(d.rejected_total()) +
                 ", \"refused_by_reason\": " + json_reasons(d.rejected) +
                 ", \"invalid_set_point\": " + u(d.invalid_sp) + ", \"lost\": " + u(d.lost) +
                 ", \"watchdog_trips\": " + u(d.watchdog_trips) + ", \"resumes\": " + u(d.resumes) +
                 ", \"resyncs\": " + u(d.resyncs) + ", \"feedback_sent\": " + u(d.fb_sent) +
                 ", \"status_sent\": " + u(d.status_sent) + "}";
        }
        c += "\n    ]\n  }";
        kv("can", c, true);
    }
    j += "}\n";
    std::FILE *f = std::fopen(path.c_str(), "w");
    if (!f) {
        err = "cannot write " + path + ": " + std::strerror(errno);
        return false;
    }
    const bool ok = std::fwrite(j.data(), 1, j.size(), f) == j.size();
    if (std::fclose(f) != 0 || !ok) {
        err = "cannot write " + path;
        return false;
    }
    return true;
}

void print_summary(std::FILE *out, const Scenario &sc, const Options &opt, const RunStats &st,
                   const Runner *runner)
{
    const char *mode =
        opt.open_loop ? (opt.lockstep ? "open-loop, as fast as possible" : "open-loop, real time")
                      : (opt.lockstep ? "lockstep" : "real time");
    (void)std::fprintf(out, "hf-plant summary: scenario %s (%s)\n", sc.name.c_str(),
                       sc.path.c_str());
    (void)std::fprintf(out, "  mode              %s, LCM %s\n", mode, opt.lcm_url.c_str());
    (void)std::fprintf(out, "  simulated         %.3f s in %.3f s wall (%.1fx real time)\n",
                       st.sim_s, st.wall_s, st.wall_s > 0.0 ? st.sim_s / st.wall_s : 0.0);
    if (opt.drop_meas > 0.0) {
        (void)std::fprintf(out,
                           "  measurements      %llu, dropped %llu at random (--drop-meas %g)\n",
                           static_cast<unsigned long long>(st.measurements),
                           static_cast<unsigned long long>(st.meas_dropped), opt.drop_meas);
    } else {
        (void)std::fprintf(out, "  measurements      %llu\n",
                           static_cast<unsigned long long>(st.measurements));
    }
    (void)std::fprintf(
        out,
        "  commands          received %llu, used %llu, missed %llu (%s), late "
        "%llu, unmatched %llu, wrong size %llu\n",
        static_cast<unsigned long long>(st.cmds_received),
        static_cast<unsigned long long>(st.cmds_used), static_cast<unsigned long long>(st.missed),
        opt.lockstep ? "timeouts" : "periods without a command",
        static_cast<unsigned long long>(st.late), static_cast<unsigned long long>(st.unmatched),
        static_cast<unsigned long long>(st.bad_msgs));
    if (opt.lockstep && !opt.open_loop) {
        (void)std::fprintf(out, "  reply wait        max %.3f ms; most consecutive timeouts %d\n",
                           st.max_wait_ms, st.max_consecutive_missed);
    }
    (void)std::fprintf(out, "  bad set points    %llu (NaN/inf, refused by the plant)\n",
                       static_cast<unsigned long long>(st.bad_commands));
    (void)std::fprintf(out, "  faults            applied %llu, rejected %llu\n",
                       static_cast<unsigned long long>(st.faults_applied),
                       static_cast<unsigned long long>(st.faults_rejected));
    (void)std::fprintf(out, "  control point err %s: max %.3f m, mean %.3f m, std %.3f m\n",
                       sc.mode == Mode::Dp ? "(from set point)" : "(from track)", st.cp_err_max_m,
                       st.cp_err_mean_m, st.cp_err_std_m);
    if (opt.cmd_timeout_s > 0.0) {
        (void)std::fprintf(out, "  command timeout   %.3f s: ramps to zero %llu, resumed %llu\n",
                           opt.cmd_timeout_s, static_cast<unsigned long long>(st.cmd_timeouts),
                           static_cast<unsigned long long>(st.cmd_resumes));
    }
    if (runner && runner->can()) {
        print_can(out, sc, *runner);
    }
    if (st.aborted_no_controller) {
        (void)std::fprintf(out, "  STOPPED: no controller answered (%d consecutive timeouts)\n",
                           opt.max_missed);
    }
    if (st.interrupted) {
        (void)std::fprintf(out, "  INTERRUPTED by signal\n");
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
