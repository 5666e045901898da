// hf-plant run loop. One iteration per measurement period T (scenario meas_period_s):
//   apply due faults -> measure -> publish measurement (+ mission until the first command)
//   -> ground truth to LCM and CSV -> get the command (lockstep: wait for the reply with the
//   same seq; real time: latest received; open loop: scenario script) -> advance the plant by
//   T (real time: in steps of dt_s paced by the wall clock) -> publish thruster feedback.
#include "runner.hpp"

#include "clock.hpp"
#include "faults.hpp"

#include "hfplant/angles.hpp"
#include "hfplant/plant.hpp"
#include "hfplant/vessel_data.hpp"

#include <holdfast/ground_truth_t.hpp>
#include <holdfast/thruster_feedback_t.hpp>
#include <holdfast/waypoints_t.hpp>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <limits>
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
              [this](const holdfast::fault_injection_t &m) { faults_.add_from_lcm(m); })
    {
        if (n_ != sc.vessel.thrusters.size() || n_ > static_cast<size_t>(kMaxThrusters)) {
            throw std::runtime_error("plant and vessel file disagree on the thruster count");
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
            } else if (opt_.lockstep) {
                if (!matcher_.wait_reply(io_, seq_, meas_pub_wall_, st_, no_command_, &g_stop)) {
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
        const holdfast::measurement_t out = to_measurement(plant_.measure(), t, seq_);
        if (st_.cmds_used == 0 && !opt_.open_loop) {
            io_.publish_mission(sc_); // until the controller has answered once
        }
        io_.publish(kChanMeas, out);
        st_.measurements++;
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

    // Real time: sub-steps of dt paced by the monotonic clock; commands arriving meanwhile
    // apply from the next sub-step on.
    void advance_real_time(double wall0, int64_t k, int64_t substeps)
    {
        matcher_.start_period();
        for (int64_t j = 0; j < substeps && !g_stop; ++j) {
            const double t_sub = static_cast<double>(k * substeps + j) * dt_;
            faults_.apply_due(t_sub, plant_);
            apply_command();
            plant_.step(dt_);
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
    (void)std::fprintf(out, "hf-plant summary: scenario %s (%s)\n", sc.name.c_str(),
                       sc.path.c_str());
    (void)std::fprintf(out, "  mode              %s, LCM %s\n", mode, opt.lcm_url.c_str());
    (void)std::fprintf(out, "  simulated         %.3f s in %.3f s wall (%.1fx real time)\n",
                       st.sim_s, st.wall_s, st.wall_s > 0.0 ? st.sim_s / st.wall_s : 0.0);
    (void)std::fprintf(out, "  measurements      %llu\n",
                       static_cast<unsigned long long>(st.measurements));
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
    if (st.aborted_no_controller) {
        (void)std::fprintf(out, "  STOPPED: no controller answered (%d consecutive timeouts)\n",
                           kMaxConsecutiveMissed);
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
