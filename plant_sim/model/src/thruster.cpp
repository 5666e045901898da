// Thruster dynamics and failures.
#include "hfplant/thruster.hpp"

#include <algorithm>
#include <cmath>

namespace hfplant
{

namespace
{
constexpr double kPi = 3.14159265358979323846;
double wrap_pi(double a)
{
    a = std::remainder(a, 2.0 * kPi);
    return a >= kPi ? a - 2.0 * kPi : a;
}
bool turns(ThrusterType t)
{
    return t == ThrusterType::Azimuth || t == ThrusterType::MainRudder;
}
} // namespace

Thruster::Thruster(const ThrusterConfig &cfg) : cfg_(cfg)
{
    if (turns(cfg_.type)) {
        angle_ = std::clamp(0.0, cfg_.angle_min_rad, cfg_.angle_max_rad);
        a_cmd_ = angle_;
    }
}

bool Thruster::full_rotation() const
{
    return cfg_.type == ThrusterType::Azimuth &&
           cfg_.angle_max_rad - cfg_.angle_min_rad >= 2.0 * kPi - 1e-6;
}

void Thruster::command(const ThrusterCommand &c)
{
    last_cmd_ = c;
    if (fail_ == FailureMode::StuckCommand) {
        return;
    }
    saturated_ = false;
    double n = c.enabled ? c.shaft_rps : 0.0;
    if (!std::isfinite(n)) {
        n = 0.0;
        bad_ = true;
        ++bad_count_;
    } else {
        bad_ = false;
    }
    const double nmax = std::sqrt(cfg_.max_fwd_N / cfg_.k_thrust_N_s2);
    const double nmin = -std::sqrt(cfg_.max_rev_N / cfg_.k_thrust_N_s2);
    if (n > nmax || n < nmin) {
        saturated_ = true;
        n = std::clamp(n, nmin, nmax);
    }
    n_cmd_ = n;
    if (turns(cfg_.type) && std::isfinite(c.angle_rad)) {
        double a = c.angle_rad;
        if (full_rotation()) {
            a = wrap_pi(a);
        } else if (a < cfg_.angle_min_rad || a > cfg_.angle_max_rad) {
            saturated_ = true;
            a = std::clamp(a, cfg_.angle_min_rad, cfg_.angle_max_rad);
        }
        a_cmd_ = a;
    }
}

void Thruster::fail(FailureMode mode, double value)
{
    if (mode == FailureMode::None) {
        clear();
        return;
    }
    if (mode == FailureMode::FeedbackLost && fail_ != FailureMode::FeedbackLost) {
        frozen_ = feedback();
    }
    fail_ = mode;
    if (mode == FailureMode::StuckAngle) {
        stuck_angle_ = std::isfinite(value) ? value : angle_;
        if (!full_rotation() && turns(cfg_.type)) {
            stuck_angle_ = std::clamp(stuck_angle_, cfg_.angle_min_rad, cfg_.angle_max_rad);
        }
        angle_ = turns(cfg_.type) ? stuck_angle_ : angle_;
    }
    if (mode == FailureMode::Derate) {
        derate_ = std::isfinite(value) ? std::clamp(value, 0.0, 1.0) : 0.0;
    }
}

void Thruster::clear()
{
    fail_ = FailureMode::None;
    derate_ = 1.0;
    command(last_cmd_);
}

void Thruster::step(double dt)
{
    if (!(dt > 0.0) || !std::isfinite(dt)) {
        return;
    }
    // shaft speed: acceleration-limited move toward the target
    const double target = (fail_ == FailureMode::Stop) ? 0.0 : n_cmd_;
    const double dn =
        std::clamp(target - n_, -cfg_.speed_rate_rps_s * dt, cfg_.speed_rate_rps_s * dt);
    n_ += dn;
    // thrust: first-order lag toward k n|n| within the (derated) rating
    double t_static = cfg_.k_thrust_N_s2 * n_ * std::fabs(n_);
    const double f = (fail_ == FailureMode::Derate) ? derate_ : 1.0;
    t_static = std::clamp(t_static, -cfg_.max_rev_N * f, cfg_.max_fwd_N * f);
    if (fail_ == FailureMode::Stop) {
        t_static = 0.0;
    }
    if (cfg_.time_const_s > 0.0) {
        thrust_ += (t_static - thrust_) * (1.0 - std::exp(-dt / cfg_.time_const_s));
    } else {
        thrust_ = t_static;
    }
    // angle: rate-limited, the force always acts along the actual angle
    if (turns(cfg_.type) && fail_ != FailureMode::StuckAngle) {
        const double step_max = cfg_.angle_rate_rad_s * dt;
        if (full_rotation()) {
            const double d = wrap_pi(a_cmd_ - angle_);
            angle_ = wrap_pi(angle_ + std::clamp(d, -step_max, step_max));
        } else {
            angle_ += std::clamp(a_cmd_ - angle_, -step_max, step_max);
            angle_ = std::clamp(angle_, cfg_.angle_min_rad, cfg_.angle_max_rad);
        }
    }
}

double Thruster::direction() const
{
    return cfg_.direction_rad + (turns(cfg_.type) ? angle_ : 0.0);
}

Force4 Thruster::force() const
{
    Force4 f{0.0, 0.0, 0.0, 0.0};
    if (cfg_.type == ThrusterType::Vertical) {
        f[2] = thrust_;
        return f;
    }
    double fx, fy;
    if (cfg_.type == ThrusterType::MainRudder && thrust_ < 0.0) {
        // astern: the rudder is outside the slipstream and gives no side force
        fx = thrust_ * std::cos(cfg_.direction_rad);
        fy = thrust_ * std::sin(cfg_.direction_rad);
    } else {
        const double d = direction();
        fx = thrust_ * std::cos(d);
        fy = thrust_ * std::sin(d);
    }
    f[0] = fx;
    f[1] = fy;
    f[3] = cfg_.x_m * fy - cfg_.y_m * fx;
    return f;
}

ThrusterFeedback Thruster::feedback() const
{
    ThrusterFeedback fb{};
    const Force4 f = force();
    fb.true_shaft_rps = n_;
    fb.true_angle_rad = turns(cfg_.type) ? angle_ : 0.0;
    fb.true_thrust_N = thrust_;
    fb.fx_N = f[0];
    fb.fy_N = f[1];
    fb.fz_N = f[2];
    fb.failure = fail_;
    fb.bad_commands = bad_count_;
    if (fail_ == FailureMode::FeedbackLost) {
        fb.shaft_rps = frozen_.shaft_rps;
        fb.angle_rad = frozen_.angle_rad;
        fb.thrust_N = frozen_.thrust_N;
    } else {
        fb.shaft_rps = fb.true_shaft_rps;
        fb.angle_rad = fb.true_angle_rad;
        fb.thrust_N = fb.true_thrust_N;
    }
    int32_t fl = 0;
    if (fail_ == FailureMode::Stop) {
        fl |= HF_PLANT_FAULT_FAILED;
    }
    if (fail_ == FailureMode::StuckAngle || fail_ == FailureMode::StuckCommand) {
        fl |= HF_PLANT_FAULT_ANGLE_STUCK;
    }
    if (saturated_) {
        fl |= HF_PLANT_FAULT_SATURATED;
    }
    if (bad_) {
        fl |= HF_PLANT_FAULT_BAD_COMMAND;
    }
    if (fail_ == FailureMode::FeedbackLost) {
        fl |= HF_PLANT_FAULT_FEEDBACK_LOST;
    }
    fb.fault_flags = fl;
    return fb;
}

} // namespace hfplant
