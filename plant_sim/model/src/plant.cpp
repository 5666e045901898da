// The Plant: hull model + thrusters + environment + sensors, fixed-step RK4.
#include "hfplant/plant.hpp"

#include "hfplant/hull.hpp"
#include "hfplant/thruster.hpp"
#include "hfplant/vessel_data.hpp"
#include "hfplant/waves.hpp"
#include "hfplant/wind.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace hfplant
{

namespace
{
constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
double wrap_pi(double a)
{
    a = std::remainder(a, 2.0 * kPi);
    return a >= kPi ? a - 2.0 * kPi : a;
}
bool finite_env(const Environment &e)
{
    for (double v :
         {e.current_speed_m_s, e.current_from_rad, e.wind_speed_m_s, e.wind_from_rad, e.hs_m,
          e.tp_s, e.gamma, e.wave_from_rad, e.omega_min_rad_s, e.omega_max_rad_s}) {
        if (!std::isfinite(v)) {
            return false;
        }
    }
    return true;
}
} // namespace

class PlantImpl
{
  public:
    PlantImpl(const VesselData &d, const Environment &env_in, const Options &opt_in)
        : data(d), env(env_in), opt(opt_in), rng(opt_in.sensor_seed)
    {
        validate(d);
        if (!finite_env(env)) {
            throw Error("environment: every value must be finite");
        }
        if (env.current_speed_m_s < 0.0 || env.wind_speed_m_s < 0.0) {
            throw Error("environment: current and wind speeds must be >= 0");
        }
        if (!(opt.internal_dt_s > 0.0) || !(opt.internal_dt_s <= 1.0)) {
            throw Error("options: internal_dt_s must be in (0, 1] s");
        }
        if (d.kind == VesselKind::Tanker3) {
            tanker = TankerModel(d.tanker);
        } else {
            rov = RovModel(d.rov);
        }
        for (const ThrusterConfig &c : d.vessel.thrusters) {
            thr.emplace_back(c);
        }
        waves = discretise(env);
        SecondOrder mode = env.second_order;
        if (d.drift.omega_rad_s.empty()) {
            mode = SecondOrder::None;
        }
        // samples on the RK4 stage grid (h/2): exact at every stage of aligned steps
        drift = SlowDrift(waves, d.drift, mode, 0.5 * opt.internal_dt_s);
        // gusts on the same stage grid; the tanker only (the ROV model has no wind load)
        gust = WindGustSeries(env, 0.5 * opt.internal_dt_s);
        env_now = env;
        update_loads();
    }

    StateVec deriv(double ts, const StateVec &s, HullLoads *l, Force4 *w2)
    {
        Force4 tau = thrust_tau;
        Force4 wave2{0.0, 0.0, 0.0, 0.0};
        if (drift.mode() != SecondOrder::None) {
            const std::array<double, 3> S = drift.evaluate(ts);
            // eq. 13: psi_r = beta_wave - psi, beta_wave = direction the waves go to
            const double psi_r = env.wave_from_rad + kPi - s[3];
            wave2[0] = drift_heading(data.drift, 0, psi_r) * S[0];
            wave2[1] = drift_heading(data.drift, 1, psi_r) * S[1];
            wave2[3] = drift_heading(data.drift, 2, psi_r) * S[2];
            for (std::size_t i = 0; i < 4; ++i) {
                tau[i] += wave2[i];
            }
        }
        if (w2) {
            *w2 = wave2;
        }
        const Environment &e = wind_at(ts);
        return data.kind == VesselKind::Tanker3 ? tanker.deriv(s, tau, e, l)
                                                : rov.deriv(s, tau, e, l);
    }

    // The environment with the true wind (mean + gust) at time ts; env itself without gusts.
    const Environment &wind_at(double ts)
    {
        if (!gust.active()) {
            return env;
        }
        double gu = 0.0, gv = 0.0;
        gust.evaluate(ts, gu, gv);
        const double along = env.wind_speed_m_s + gu;
        env_now.wind_speed_m_s = std::hypot(along, gv);
        env_now.wind_from_rad = env.wind_from_rad + std::atan2(gv, along);
        return env_now;
    }

    void sum_thrust()
    {
        thrust_tau = {0.0, 0.0, 0.0, 0.0};
        for (const auto &th : thr) {
            const Force4 f = th.force();
            for (std::size_t i = 0; i < 4; ++i) {
                thrust_tau[i] += f[i];
            }
        }
        if (data.kind == VesselKind::Tanker3) {
            thrust_tau[2] = 0.0; // 3 DOF: vertical thrusters act on no modelled DOF
        }
    }

    void rk4(double h)
    {
        sum_thrust(); // held over the step (zero-order hold of the actuators)
        const StateVec &y = x;
        StateVec k1 = deriv(t, y, nullptr, nullptr);
        StateVec y2, y3, y4;
        for (std::size_t i = 0; i < 8; ++i) {
            y2[i] = y[i] + 0.5 * h * k1[i];
        }
        StateVec k2 = deriv(t + 0.5 * h, y2, nullptr, nullptr);
        for (std::size_t i = 0; i < 8; ++i) {
            y3[i] = y[i] + 0.5 * h * k2[i];
        }
        StateVec k3 = deriv(t + 0.5 * h, y3, nullptr, nullptr);
        for (std::size_t i = 0; i < 8; ++i) {
            y4[i] = y[i] + h * k3[i];
        }
        StateVec k4 = deriv(t + h, y4, nullptr, nullptr);
        StateVec yn;
        bool ok = true;
        for (std::size_t i = 0; i < 8; ++i) {
            yn[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            ok = ok && std::isfinite(yn[i]);
        }
        if (ok) {
            x = yn;
        } else {
            ++nonfinite_steps; // keep the last finite state; counted, never propagated
        }
        x[3] = wrap_pi(x[3]);
        if (data.kind == VesselKind::Tanker3) {
            x[2] = 0.0;
            x[6] = 0.0;
        }
        for (auto &th : thr) {
            th.step(h);
        }
        t += h;
        const double g = t / opt.internal_dt_s, gr = std::nearbyint(g);
        if (std::fabs(g - gr) < 1e-7) {
            t = gr * opt.internal_dt_s;
        }
    }

    void update_loads()
    {
        sum_thrust();
        HullLoads hl;
        Force4 w2;
        deriv(t, x, &hl, &w2);
        loads.current = hl.current;
        loads.wind = hl.wind;
        loads.linear_damping = hl.linear_damping;
        loads.coriolis = hl.coriolis;
        loads.wave2 = w2;
        loads.thrust = thrust_tau;
        const Environment &e = wind_at(t);
        loads.wind_speed_m_s = e.wind_speed_m_s;
        loads.wind_from_rad = e.wind_from_rad;
    }

    WaveMotion wf() const
    {
        if (!env.first_order || waves.empty()) {
            WaveMotion m{};
            m.elevation_m = wave_elevation(waves, t);
            return m;
        }
        return wf_motion(waves, data.rao, env.wave_from_rad + kPi - x[3], t);
    }

    double gauss(double sigma)
    {
        if (!opt.sensor_noise || !(sigma > 0.0)) {
            return 0.0;
        }
        return sigma * nd(rng);
    }

    Measurement measure();
    // A frozen channel `ch` of m (its fresh sample computed, noise drawn) -> the held value.
    void apply_freeze(int ch, Measurement &m);

    VesselData data;
    Environment env;
    Options opt;
    TankerModel tanker;
    RovModel rov;
    std::vector<Thruster> thr;
    std::vector<WaveComponent> waves;
    SlowDrift drift;
    WindGustSeries gust;
    Environment env_now; // env with the instantaneous wind (gusts)
    StateVec x{};
    double t = 0.0;
    Force4 thrust_tau{};
    Loads loads;
    uint64_t nonfinite_steps = 0;
    // sensors
    std::mt19937_64 rng;
    std::normal_distribution<double> nd{0.0, 1.0};
    std::uniform_real_distribution<double> ud{0.0, 1.0};
    double next_pos_t = 0.0, next_hdg_t = 0.0, last_pos_t = -1.0;
    double gm_n = 0.0, gm_e = 0.0;
    double dropout_until = -1.0;
    bool forced_out[6] = {false, false, false, false, false, false};
    // sensor freeze: frozen[ch] = held; hold_ok[ch] = held[ch] holds that channel's value
    bool frozen[6] = {false, false, false, false, false, false};
    bool hold_ok[6] = {false, false, false, false, false, false};
    Measurement held[6]{};
    Measurement last{};
    bool have_last = false;
};

Measurement PlantImpl::measure()
{
    const SensorParams &sp = data.sensors;
    Measurement m = have_last ? last : Measurement{};
    m.time_s = t;
    const double eps = 1e-9;
    const WaveMotion w = wf();
    const double psi = x[3];
    const double psit = psi + w.yaw_rad; // total heading
    m.pos_fresh = false;
    m.heading_fresh = false;

    if (t + eps >= next_pos_t || !have_last) {
        m.pos_fresh = true;
        const double period = 1.0 / sp.pos_rate_hz;
        while (next_pos_t <= t + eps) {
            next_pos_t += period;
        }
        const double dts = last_pos_t < 0.0 ? period : t - last_pos_t;
        last_pos_t = t;
        // Gauss-Markov (multipath) bias, exact discretisation
        if (opt.sensor_noise && sp.pos_gm_sigma_m > 0.0) {
            const double a = std::exp(-dts / sp.pos_gm_tau_s);
            const double q = sp.pos_gm_sigma_m * std::sqrt(1.0 - a * a);
            gm_n = a * gm_n + q * nd(rng);
            gm_e = a * gm_e + q * nd(rng);
        }
        // random dropouts: Poisson starts, exponential lengths
        if (opt.sensor_noise && sp.pos_dropout_rate_hz > 0.0 && t >= dropout_until) {
            if (ud(rng) < 1.0 - std::exp(-sp.pos_dropout_rate_hz * dts)) {
                dropout_until = t - sp.pos_dropout_mean_s * std::log(1.0 - ud(rng));
            }
        }
        const bool out = forced_out[0] || t < dropout_until;
        // antenna position including WF motion
        const double cps = std::cos(psi), sps = std::sin(psi);
        const double on = x[0] + cps * w.surge_m - sps * w.sway_m;
        const double oe = x[1] + sps * w.surge_m + cps * w.sway_m;
        const double ct = std::cos(psit), st = std::sin(psit);
        const double an = on + ct * sp.antenna_m[0] - st * sp.antenna_m[1];
        const double ae = oe + st * sp.antenna_m[0] + ct * sp.antenna_m[1];
        if (out) {
            m.pos_valid = false;
            m.north_m = m.east_m = m.antenna_north_m = m.antenna_east_m = kNaN;
        } else {
            m.pos_valid = true;
            m.antenna_north_m = an + gm_n + gauss(sp.pos_sigma_m);
            m.antenna_east_m = ae + gm_e + gauss(sp.pos_sigma_m);
            // lever arm removed with the measured heading (computed below for this instant)
            m.north_m = m.antenna_north_m;
            m.east_m = m.antenna_east_m;
        }
    }
    bool pos_held = false, pos_first_held = false;
    if (m.pos_fresh && frozen[0] && !forced_out[0]) {
        const bool had = hold_ok[0];
        apply_freeze(0, m);
        pos_held = had && m.pos_valid;
        pos_first_held = !had && hold_ok[0];
    }
    if (t + eps >= next_hdg_t || !have_last) {
        m.heading_fresh = true;
        const double period = 1.0 / sp.heading_rate_hz;
        while (next_hdg_t <= t + eps) {
            next_hdg_t += period;
        }
        m.heading_valid = !forced_out[1];
        m.heading_rad = m.heading_valid ? wrap_pi(psit + gauss(sp.heading_sigma_rad)) : kNaN;
        m.yaw_rate_valid = !forced_out[3];
        m.yaw_rate_rad_s =
            m.yaw_rate_valid ? x[7] + w.yaw_rad_s + gauss(sp.yaw_rate_sigma_rad_s) : kNaN;
        m.vel_valid = sp.has_vel && !forced_out[2];
        m.u_m_s = m.vel_valid ? x[4] + w.surge_m_s + gauss(sp.vel_sigma_m_s) : kNaN;
        m.v_m_s = m.vel_valid ? x[5] + w.sway_m_s + gauss(sp.vel_sigma_m_s) : kNaN;
        m.depth_valid = sp.has_depth && !forced_out[4];
        m.depth_m = m.depth_valid ? x[2] + gauss(sp.depth_sigma_m) : kNaN;
        m.wind_valid = sp.has_wind && !forced_out[5];
        if (m.wind_valid) {
            double uw, vw;
            const Environment &e = wind_at(t);
            current_body(e.wind_speed_m_s, e.wind_from_rad, psi, uw, vw);
            const double ur = x[4] - uw, vr = x[5] - vw;
            m.wind_speed_m_s = std::max(0.0, std::hypot(ur, vr) + gauss(sp.wind_sigma_m_s));
            m.wind_from_body_rad = wrap_pi(std::atan2(vr, ur));
        } else {
            m.wind_speed_m_s = m.wind_from_body_rad = kNaN;
        }
        for (int ch = 1; ch < 6; ++ch) {
            if (frozen[ch] && !forced_out[ch]) {
                apply_freeze(ch, m);
            }
        }
    }
    if (m.pos_fresh && m.pos_valid && !pos_held) {
        // origin from the antenna with the measured heading (or the true one without compass)
        const double hd = std::isfinite(m.heading_rad) ? m.heading_rad : psit;
        const double ct = std::cos(hd), st = std::sin(hd);
        m.north_m = m.antenna_north_m - (ct * sp.antenna_m[0] - st * sp.antenna_m[1]);
        m.east_m = m.antenna_east_m - (st * sp.antenna_m[0] + ct * sp.antenna_m[1]);
        if (pos_first_held) {
            held[0] = m; // the first valid fix after the freeze, as derived
        }
    }
    last = m;
    have_last = true;
    return m;
}

void PlantImpl::apply_freeze(int ch, Measurement &m)
{
    // the channel's fields: valid flag and values
    const auto copy = [ch](const Measurement &from, Measurement &to) {
        switch (ch) {
        case 0:
            to.pos_valid = from.pos_valid;
            to.north_m = from.north_m;
            to.east_m = from.east_m;
            to.antenna_north_m = from.antenna_north_m;
            to.antenna_east_m = from.antenna_east_m;
            break;
        case 1:
            to.heading_valid = from.heading_valid;
            to.heading_rad = from.heading_rad;
            break;
        case 2:
            to.vel_valid = from.vel_valid;
            to.u_m_s = from.u_m_s;
            to.v_m_s = from.v_m_s;
            break;
        case 3:
            to.yaw_rate_valid = from.yaw_rate_valid;
            to.yaw_rate_rad_s = from.yaw_rate_rad_s;
            break;
        case 4:
            to.depth_valid = from.depth_valid;
            to.depth_m = from.depth_m;
            break;
        default:
            to.wind_valid = from.wind_valid;
            to.wind_speed_m_s = from.wind_speed_m_s;
            to.wind_from_body_rad = from.wind_from_body_rad;
            break;
        }
    };
    if (hold_ok[ch]) {
        copy(held[ch], m);
        return;
    }
    const bool valid[6] = {m.pos_valid,      m.heading_valid, m.vel_valid,
                           m.yaw_rate_valid, m.depth_valid,   m.wind_valid};
    if (valid[ch]) { // no valid sample before the freeze: this first valid one is held
        copy(m, held[ch]);
        hold_ok[ch] = true;
    }
}

// ---- Plant ---------------------------------------------------------------------------------

Plant Plant::load(const std::string &vessel_file, const Environment &env, const Options &opt)
{
    return Plant(load_vessel_data(vessel_file), env, opt);
}

Plant::Plant(const VesselData &data, const Environment &env, const Options &opt)
    : impl_(std::make_unique<PlantImpl>(data, env, opt))
{
}
Plant::Plant(const Plant &o) : impl_(std::make_unique<PlantImpl>(*o.impl_)) {}
Plant &Plant::operator=(const Plant &o)
{
    if (this != &o) {
        impl_ = std::make_unique<PlantImpl>(*o.impl_);
    }
    return *this;
}
Plant::Plant(Plant &&) noexcept = default;
Plant &Plant::operator=(Plant &&) noexcept = default;
Plant::~Plant() = default;

void Plant::set_state(const State &s)
{
    for (double v :
         {s.time_s, s.x_m, s.y_m, s.z_m, s.psi_rad, s.u_m_s, s.v_m_s, s.w_m_s, s.r_rad_s}) {
        if (!std::isfinite(v)) {
            throw Error("set_state: every value must be finite");
        }
    }
    if (s.time_s < 0.0) {
        throw Error("set_state: time must be >= 0");
    }
    PlantImpl &p = *impl_;
    p.x = {s.x_m, s.y_m, s.z_m, wrap_pi(s.psi_rad), s.u_m_s, s.v_m_s, s.w_m_s, s.r_rad_s};
    if (p.data.kind == VesselKind::Tanker3) {
        p.x[2] = p.x[6] = 0.0;
    }
    p.t = s.time_s;
    p.next_pos_t = p.next_hdg_t = s.time_s;
    p.have_last = false;
    p.update_loads();
}

std::size_t Plant::thruster_count() const
{
    return impl_->thr.size();
}

void Plant::set_thruster_commands(const ThrusterCommand *cmd, std::size_t n)
{
    if (!cmd) {
        return;
    }
    n = std::min(n, impl_->thr.size());
    for (std::size_t i = 0; i < n; ++i) {
        impl_->thr[i].command(cmd[i]);
    }
}

void Plant::inject_failure(std::size_t index, FailureMode mode, double value)
{
    if (index < impl_->thr.size()) {
        impl_->thr[index].fail(mode, value);
    }
}

void Plant::clear_failure(std::size_t index)
{
    if (index < impl_->thr.size()) {
        impl_->thr[index].clear();
    }
}

void Plant::step(double dt)
{
    if (!(dt > 0.0) || !std::isfinite(dt)) {
        return;
    }
    PlantImpl &p = *impl_;
    const double h0 = p.opt.internal_dt_s;
    const double t_end = p.t + dt;
    while (t_end - p.t > 1e-9 * h0) {
        p.rk4(std::min(h0, t_end - p.t));
    }
    p.update_loads();
}

State Plant::state() const
{
    const PlantImpl &p = *impl_;
    State s;
    s.time_s = p.t;
    s.x_m = p.x[0];
    s.y_m = p.x[1];
    s.z_m = p.x[2];
    s.psi_rad = wrap_pi(p.x[3]);
    s.u_m_s = p.x[4];
    s.v_m_s = p.x[5];
    s.w_m_s = p.x[6];
    s.r_rad_s = p.x[7];
    return s;
}

ThrusterFeedback Plant::thruster_feedback(std::size_t i) const
{
    return i < impl_->thr.size() ? impl_->thr[i].feedback() : ThrusterFeedback{};
}

Loads Plant::loads() const
{
    return impl_->loads;
}

WaveMotion Plant::wave_motion() const
{
    return impl_->wf();
}

std::array<double, 2> Plant::point_ned(double xb, double yb) const
{
    const PlantImpl &p = *impl_;
    const double c = std::cos(p.x[3]), s = std::sin(p.x[3]);
    return {p.x[0] + c * xb - s * yb, p.x[1] + s * xb + c * yb};
}

Measurement Plant::measure()
{
    return impl_->measure();
}

void Plant::set_sensor_dropout(SensorChannel ch, bool out)
{
    impl_->forced_out[static_cast<int>(ch)] = out;
}

void Plant::set_sensor_freeze(SensorChannel ch, bool frozen)
{
    PlantImpl &p = *impl_;
    const int c = static_cast<int>(ch);
    if (frozen == p.frozen[c]) {
        return; // a second freeze keeps the value held by the first
    }
    p.frozen[c] = frozen;
    p.hold_ok[c] = false;
    if (frozen && p.have_last) {
        const Measurement &l = p.last;
        const bool valid[6] = {l.pos_valid,      l.heading_valid, l.vel_valid,
                               l.yaw_rate_valid, l.depth_valid,   l.wind_valid};
        if (valid[c]) {
            p.held[c] = l;
            p.hold_ok[c] = true;
        }
    }
}

const VesselData &Plant::vessel() const
{
    return impl_->data;
}

const Environment &Plant::environment() const
{
    return impl_->env;
}

} // namespace hfplant
