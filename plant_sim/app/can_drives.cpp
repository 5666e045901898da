// Emulated thruster drives on the holdfast CAN bus (can_drives.hpp, docs/can-drives.md).
#include "can_drives.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hfapp
{

// The plant's fault bits and the CAN protocol's are one set of numbers (docs/can.md).
static_assert(static_cast<int>(hfplant::HF_PLANT_FAULT_FAILED) ==
                      static_cast<int>(HF_CAN_FAULT_FAILED) &&
                  static_cast<int>(hfplant::HF_PLANT_FAULT_ANGLE_STUCK) ==
                      static_cast<int>(HF_CAN_FAULT_ANGLE_STUCK) &&
                  static_cast<int>(hfplant::HF_PLANT_FAULT_SATURATED) ==
                      static_cast<int>(HF_CAN_FAULT_SATURATED) &&
                  static_cast<int>(hfplant::HF_PLANT_FAULT_BAD_COMMAND) ==
                      static_cast<int>(HF_CAN_FAULT_BAD_COMMAND),
              "plant fault bits != HF_CAN_FAULT_*");

namespace
{

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

// Limit margins of a set point (docs/can-drives.md): 1 % of the larger rating plus one wire
// step, so a controller sending exactly its rating, rounded to the wire, is never refused.
constexpr double kLimitFraction = 0.01;
constexpr double kThrustStep_N = 0.25;
constexpr double kSpeedStep_rps = 0.001 / 60.0;
constexpr double kAngleMargin_rad = 0.01;

// Feedback ranges of the DBC (ThrFb): a value beyond is sent Invalid.
constexpr double kFbThrustMax_N = 2.0e6;
constexpr double kFbSpeedMax_rps = 4000.0 / 60.0;
constexpr double kFbAngleMax_rad = 3.1424;

} // namespace

bool resync(hf_can_seq_t *seq, uint8_t counter, uint8_t last_accepted)
{
    if (!seq->synced || counter == last_accepted) {
        return false;
    }
    hf_can_seq_reset(seq);
    return true;
}

namespace
{

Reject reject_of(hf_can_status_t st)
{
    switch (st) {
    case HF_CAN_E_DLC:
        return Reject::Length;
    case HF_CAN_E_ID:
        return Reject::Id;
    case HF_CAN_E_CRC:
        return Reject::Crc;
    case HF_CAN_E_REPEAT:
        return Reject::Repeat;
    case HF_CAN_E_SEQUENCE:
        return Reject::Sequence;
    default: // HF_CAN_E_RANGE (HF_CAN_E_ARG cannot come from a frame)
        return Reject::Range;
    }
}

float fb_value(double v, double lim)
{
    return std::isfinite(v) && std::fabs(v) <= lim ? static_cast<float>(v)
                                                   : std::numeric_limits<float>::quiet_NaN();
}

bool full_rotation(const hfplant::ThrusterConfig &c)
{
    return c.type == hfplant::ThrusterType::Azimuth &&
           c.angle_max_rad - c.angle_min_rad >= 2.0 * kPi - 1e-6;
}

double shaft_rps_of(double thrust_N, double k_N_s2)
{
    return std::copysign(std::sqrt(std::fabs(thrust_N) / k_N_s2), thrust_N);
}

} // namespace

std::string check_drive_config(const DriveConfig &c)
{
    if (!(std::isfinite(c.watchdog_s) && c.watchdog_s > 0.0)) {
        return "watchdog_s must be a number > 0";
    }
    if (!(std::isfinite(c.heartbeat_timeout_s) && c.heartbeat_timeout_s >= 0.0)) {
        return "heartbeat_timeout_s must be a number >= 0";
    }
    if (!(std::isfinite(c.ramp_time_s) && c.ramp_time_s > 0.0)) {
        return "ramp_time_s must be a number > 0";
    }
    if (c.max_lost > 14) {
        return "max_lost must be 0..14";
    }
    if (!(std::isfinite(c.status_period_s) && c.status_period_s > 0.0)) {
        return "status_period_s must be a number > 0";
    }
    return "";
}

const char *reject_name(Reject r)
{
    switch (r) {
    case Reject::Length:
        return "length";
    case Reject::Id:
        return "id";
    case Reject::Crc:
        return "crc";
    case Reject::Range:
        return "range";
    case Reject::Limit:
        return "limit";
    case Reject::Repeat:
        return "repeat";
    case Reject::Sequence:
        return "sequence";
    default:
        return "?";
    }
}

uint64_t DriveCounters::rejected_total() const
{
    uint64_t s = 0;
    for (const uint64_t r : rejected) {
        s += r;
    }
    return s;
}

// ---- RampToZero -------------------------------------------------------------------------------
RampToZero::RampToZero(const hfplant::ThrusterConfig &cfg, double ramp_time_s)
    : k_N_s2_(cfg.k_thrust_N_s2), max_fwd_N_(cfg.max_fwd_N), max_rev_N_(cfg.max_rev_N),
      rate_N_s_(std::max(cfg.max_fwd_N, cfg.max_rev_N) / ramp_time_s)
{
}

void RampToZero::start(const hfplant::ThrusterCommand &held, double t_start_s)
{
    const double n = held.enabled && std::isfinite(held.shaft_rps) ? held.shaft_rps : 0.0;
    thrust0_N_ = std::clamp(k_N_s2_ * n * std::fabs(n), -max_rev_N_, max_fwd_N_);
    angle_rad_ = held.angle_rad;
    t_start_s_ = t_start_s;
}

double RampToZero::thrust_at(double t_s) const
{
    const double elapsed = std::max(0.0, t_s - t_start_s_);
    return std::copysign(std::max(0.0, std::fabs(thrust0_N_) - rate_N_s_ * elapsed), thrust0_N_);
}

hfplant::ThrusterCommand RampToZero::at(double t_s) const
{
    return hfplant::ThrusterCommand{shaft_rps_of(thrust_at(t_s), k_N_s2_), angle_rad_, true};
}

// ---- CanDrive ---------------------------------------------------------------------------------
CanDrive::CanDrive(uint8_t index, const hfplant::ThrusterConfig &cfg, const DriveConfig &dc)
    : index_(index), cfg_(cfg), dc_(dc), ramp_(cfg, dc.ramp_time_s)
{
    const hf_can_seq_config_t sc{dc.max_lost, dc.max_repeat};
    if (index >= HF_CAN_MAX_THRUSTERS || hf_can_seq_init(&seq_, &sc) != HF_CAN_OK) {
        throw std::invalid_argument("CanDrive: thruster index or counter tolerance out of range");
    }
    saved_ = seq_;
    held_.angle_rad = kNaN; // no command yet: zero speed, angle where it is
}

void CanDrive::count_reject(hf_can_status_t st)
{
    cnt_.rejected[static_cast<std::size_t>(reject_of(st))]++;
    bad_last_ = true;
    e2e_ = true;
}

// A refused jump leaves the codec resynchronised to the stray counter; the sequence as it was
// before is kept too, and a frame continuing it is accepted (so one replayed frame costs no
// genuine one). A frame continuing the jumped-to sequence is accepted as well (a sender that
// restarted its counter), as hf_can_seq_check() alone does.
hf_can_status_t CanDrive::check_counter(uint8_t counter)
{
    if (have_saved_) {
        hf_can_seq_t trial = saved_;
        if (hf_can_seq_check(&trial, counter) == HF_CAN_OK) {
            cnt_.lost += trial.n_lost - saved_.n_lost;
            seq_ = trial;
            have_saved_ = false;
            return HF_CAN_OK;
        }
    }
    const hf_can_seq_t before = seq_;
    const hf_can_status_t st = hf_can_seq_check(&seq_, counter);
    if (st == HF_CAN_OK) {
        cnt_.lost += seq_.n_lost - before.n_lost;
        have_saved_ = false;
    } else if (st == HF_CAN_E_SEQUENCE && !have_saved_) {
        saved_ = before;
        have_saved_ = true;
    }
    return st;
}

bool CanDrive::within_limits(const hf_can_thr_cmd_t &c) const
{
    const double fwd = cfg_.max_fwd_N, rev = cfg_.max_rev_N;
    if (c.sp_mode == HF_CAN_SP_THRUST && std::isfinite(c.thrust_N)) {
        const double tol = kLimitFraction * std::max(fwd, rev) + kThrustStep_N;
        const double t = static_cast<double>(c.thrust_N);
        if (t > fwd + tol || t < -rev - tol) {
            return false;
        }
    }
    if (c.sp_mode == HF_CAN_SP_SPEED && std::isfinite(c.speed_rps)) {
        const double nf = std::sqrt(fwd / cfg_.k_thrust_N_s2);
        const double nr = std::sqrt(rev / cfg_.k_thrust_N_s2);
        const double tol = kLimitFraction * std::max(nf, nr) + kSpeedStep_rps;
        const double n = static_cast<double>(c.speed_rps);
        if (n > nf + tol || n < -nr - tol) {
            return false;
        }
    }
    if (std::isfinite(c.angle_rad) && cfg_.rotates() && !full_rotation(cfg_)) {
        const double a = static_cast<double>(c.angle_rad);
        if (a < cfg_.angle_min_rad - kAngleMargin_rad ||
            a > cfg_.angle_max_rad + kAngleMargin_rad) {
            return false;
        }
    }
    return true;
}

hf_can_status_t CanDrive::on_command(const hf_can_frame_t &f, double t_s)
{
    hf_can_thr_cmd_t c{};
    hf_can_status_t st = hf_can_unpack_thr_cmd(&f, &c);
    if (st == HF_CAN_OK && c.thruster != index_) {
        st = HF_CAN_E_ID;
    }
    if (st == HF_CAN_OK) {
        // After a silence of watchdog_s or more (the drive timed out) the first frame whose
        // CRC checks re-synchronises the sequence (AUTOSAR E2E after a timeout): any step but
        // a repeat of the last accepted counter (a replayed last frame stays refused).
        if (has_cmd_ && t_s - last_cmd_t_s_ >= dc_.watchdog_s) {
            if (have_saved_) { // a stray jump during the silence is forgotten
                seq_ = saved_;
                have_saved_ = false;
            }
            if (resync(&seq_, c.counter, last_.counter)) {
                cnt_.resyncs++;
            }
        }
        st = check_counter(c.counter);
    }
    if (st != HF_CAN_OK) {
        count_reject(st);
        return st;
    }
    if (!within_limits(c)) {
        cnt_.rejected[static_cast<std::size_t>(Reject::Limit)]++;
        bad_last_ = true;
        e2e_ = true;
        return HF_CAN_E_RANGE;
    }
    cnt_.accepted++;
    has_cmd_ = true;
    last_ = c;
    last_cmd_t_s_ = t_s;
    // thrust set point -> shaft speed through thrust = k n|n| (the plant takes a speed)
    const double sp = c.sp_mode == HF_CAN_SP_THRUST ? static_cast<double>(c.thrust_N)
                                                    : static_cast<double>(c.speed_rps);
    const bool invalid = !std::isfinite(sp);
    if (invalid) {
        cnt_.invalid_sp++; // an Invalid set point: the drive stops (zero speed)
    }
    held_.shaft_rps = invalid                         ? 0.0
                      : c.sp_mode == HF_CAN_SP_THRUST ? shaft_rps_of(sp, cfg_.k_thrust_N_s2)
                                                      : sp;
    held_.angle_rad = static_cast<double>(c.angle_rad); // NaN: hold (the plant's convention)
    held_.enabled = c.enable;
    bad_last_ = invalid;
    return HF_CAN_OK;
}

hfplant::ThrusterCommand CanDrive::output(double t_s, double hb_expiry_s)
{
    if (!has_cmd_) {
        return held_;
    }
    const double expiry = std::min(last_cmd_t_s_ + dc_.watchdog_s, hb_expiry_s);
    if (t_s < expiry) {
        if (ramping_) {
            ramping_ = false;
            cnt_.resumes++;
        }
        return held_;
    }
    if (!ramping_) {
        ramping_ = true;
        cnt_.watchdog_trips++;
        ramp_.start(held_, expiry);
        // docs/can.md: the first valid command after the timeout re-synchronises the counter
        // (on_command)
    }
    return ramp_.at(t_s);
}

uint8_t CanDrive::fault_bits(const hfplant::ThrusterFeedback &fb, bool power_lost) const
{
    int b = fb.fault_flags & (HF_CAN_FAULT_FAILED | HF_CAN_FAULT_ANGLE_STUCK |
                              HF_CAN_FAULT_SATURATED | HF_CAN_FAULT_BAD_COMMAND);
    if (power_lost) {
        b |= HF_CAN_FAULT_POWER_LOST;
    }
    if (bad_last_) {
        b |= HF_CAN_FAULT_BAD_COMMAND;
    }
    if (!has_cmd_ || ramping_) {
        b |= HF_CAN_FAULT_NO_COMMAND;
    }
    return static_cast<uint8_t>(b & HF_CAN_FAULT_MASK);
}

bool CanDrive::feedback_frame(const hfplant::ThrusterFeedback &fb, bool power_lost,
                              hf_can_frame_t &out)
{
    if (fb.failure == hfplant::FailureMode::FeedbackLost) {
        return false;
    }
    hf_can_thr_fb_t m{};
    m.thruster = index_;
    m.thrust_N = fb_value(fb.thrust_N, kFbThrustMax_N);
    m.speed_rps = fb_value(fb.shaft_rps, kFbSpeedMax_rps);
    m.angle_rad = fb_value(fb.angle_rad, kFbAngleMax_rad);
    m.faults = fault_bits(fb, power_lost);
    m.counter = fb_counter_;
    if (hf_can_pack_thr_fb(&m, &out) != HF_CAN_OK) {
        // a value that rounds beyond its range on the wire: Invalid rather than no frame
        m.thrust_N = m.speed_rps = m.angle_rad = std::numeric_limits<float>::quiet_NaN();
        (void)hf_can_pack_thr_fb(&m, &out);
    }
    fb_counter_ = hf_can_counter_next(fb_counter_);
    cnt_.fb_sent++;
    return true;
}

bool CanDrive::status_frame(const hfplant::ThrusterFeedback &fb, bool power_lost, bool hb_lost,
                            hf_can_frame_t &out)
{
    if (fb.failure == hfplant::FailureMode::FeedbackLost) {
        return false;
    }
    hf_can_drv_status_t m{};
    m.thruster = index_;
    m.state = power_lost                                  ? HF_CAN_DRV_OFF
              : fb.failure == hfplant::FailureMode::Stop  ? HF_CAN_DRV_TRIPPED
              : (!has_cmd_ || ramping_ || !held_.enabled) ? HF_CAN_DRV_READY
                                                          : HF_CAN_DRV_RUNNING;
    m.dc_link_V = power_lost ? 0.0F : std::numeric_limits<float>::quiet_NaN();
    m.motor_temp_degC = std::numeric_limits<float>::quiet_NaN();
    m.faults = fault_bits(fb, power_lost);
    int df = 0;
    if (e2e_) {
        df |= HF_CAN_DRVF_E2E;
    }
    if (hb_lost) {
        df |= HF_CAN_DRVF_HEARTBEAT_LOST;
    }
    if (power_lost) {
        df |= HF_CAN_DRVF_DC_UNDERVOLTAGE;
    }
    m.drive_faults = static_cast<uint8_t>(df);
    m.rx_errors = static_cast<uint8_t>(std::min<uint64_t>(255, cnt_.rejected_total()));
    m.counter = st_counter_;
    if (hf_can_pack_drv_status(&m, &out) != HF_CAN_OK) {
        return false; // cannot happen: every field is in range by construction
    }
    st_counter_ = hf_can_counter_next(st_counter_);
    e2e_ = false;
    cnt_.status_sent++;
    return true;
}

// ---- CanDriveBus ------------------------------------------------------------------------------
CanDriveBus::CanDriveBus(const std::vector<hfplant::ThrusterConfig> &thrusters,
                         const DriveConfig &dc)
    : dc_(dc)
{
    const std::string bad = check_drive_config(dc);
    if (!bad.empty()) {
        throw std::invalid_argument("CAN drives: " + bad);
    }
    if (thrusters.empty() || thrusters.size() > HF_CAN_MAX_THRUSTERS) {
        throw std::invalid_argument("CAN drives: 1..16 thrusters on one bus");
    }
    drives_.reserve(thrusters.size());
    for (std::size_t i = 0; i < thrusters.size(); ++i) {
        drives_.emplace_back(static_cast<uint8_t>(i), thrusters[i], dc);
    }
    const hf_can_seq_config_t sc{dc.max_lost, dc.max_repeat};
    (void)hf_can_seq_init(&hb_seq_, &sc); // valid: checked above
}

void CanDriveBus::receive(const hf_can_frame_t &f, double t_s)
{
    cnt_.frames++;
    uint8_t i = 0;
    const hf_can_kind_t kind = hf_can_frame_kind(f.id, &i);
    if (kind == HF_CAN_KIND_THR_CMD) {
        if (i >= drives_.size()) {
            cnt_.no_drive++;
            return;
        }
        (void)drives_[i].on_command(f, t_s);
        return;
    }
    if (kind != HF_CAN_KIND_HEARTBEAT) {
        cnt_.foreign++;
        return;
    }
    hf_can_heartbeat_t hb{};
    hf_can_status_t st = hf_can_unpack_heartbeat(&f, &hb);
    if (st == HF_CAN_OK) {
        // the heartbeat back after its timeout: re-synchronised as a drive's commands
        if (hb_seen_ && dc_.heartbeat_timeout_s > 0.0 &&
            t_s >= hb_last_t_s_ + dc_.heartbeat_timeout_s) {
            (void)resync(&hb_seq_, hb.counter, hb_last_counter_);
        }
        st = hf_can_seq_check(&hb_seq_, hb.counter);
    }
    if (st != HF_CAN_OK) {
        cnt_.hb_rejected[static_cast<std::size_t>(reject_of(st))]++;
        return;
    }
    if (hb.n_thrusters != drives_.size()) {
        cnt_.hb_mismatch++;
        return;
    }
    cnt_.hb_accepted++;
    hb_last_counter_ = hb.counter;
    hb_seen_ = true;
    hb_last_t_s_ = t_s;
}

bool CanDriveBus::heartbeat_lost(double t_s) const
{
    return hb_seen_ && dc_.heartbeat_timeout_s > 0.0 &&
           t_s >= hb_last_t_s_ + dc_.heartbeat_timeout_s;
}

double CanDriveBus::hb_expiry(double t_s)
{
    if (!hb_seen_ || dc_.heartbeat_timeout_s <= 0.0) {
        return kInf;
    }
    const double e = hb_last_t_s_ + dc_.heartbeat_timeout_s;
    if (t_s >= e && !hb_lost_) {
        hb_lost_ = true;
        cnt_.hb_timeouts++;
    } else if (t_s < e) {
        hb_lost_ = false;
    }
    return e;
}

void CanDriveBus::outputs(double t_s, hfplant::ThrusterCommand *cmd)
{
    const double e = hb_expiry(t_s);
    for (std::size_t i = 0; i < drives_.size(); ++i) {
        cmd[i] = drives_[i].output(t_s, e);
    }
}

void CanDriveBus::transmit(double t_s, const hfplant::ThrusterFeedback *fb,
                           uint32_t power_lost_mask, std::vector<hf_can_frame_t> &out)
{
    hf_can_frame_t f{};
    for (std::size_t i = 0; i < drives_.size(); ++i) {
        if (drives_[i].feedback_frame(fb[i], (power_lost_mask >> i) & 1u, f)) {
            out.push_back(f);
        }
    }
    if (!status_started_) {
        status_started_ = true;
        next_status_t_s_ = t_s;
    }
    if (t_s + 1e-9 < next_status_t_s_) {
        return;
    }
    const bool hb_lost = heartbeat_lost(t_s);
    for (std::size_t i = 0; i < drives_.size(); ++i) {
        if (drives_[i].status_frame(fb[i], (power_lost_mask >> i) & 1u, hb_lost, f)) {
            out.push_back(f);
        }
    }
    while (next_status_t_s_ <= t_s + 1e-9) {
        next_status_t_s_ += dc_.status_period_s;
    }
}

} // namespace hfapp
