/// @file can_drives.hpp
/// Emulated thruster drives on the holdfast CAN bus (docs/can-drives.md, protocol docs/can.md):
/// pure logic, no socket and no clock of its own (the caller passes the time, simulated
/// seconds). Per thruster one drive that
///  - decodes its ThrCmd frames and refuses a wrong length, a bad CRC, a value outside the DBC
///    range, a set point beyond the thruster's rating or angle sector, a repeated counter and a
///    counter jump beyond the configured tolerance, each counted per drive and per reason; a
///    refused frame changes nothing (the last valid command stays);
///  - gives the simulated thruster the set point of the last valid command;
///  - ramps the thrust set point linearly to zero (RampToZero, rating / ramp_time_s per second,
///    angle held) when no valid command arrived for watchdog_s, or when the controller
///    heartbeat, once seen, stopped for heartbeat_timeout_s; a valid command ends the ramp;
///  - packs ThrFb (actual speed, angle, thrust estimate and fault bits from the plant's
///    injected faults) and DrvStatus frames with their own counters and CRC.
/// The bus (CanDriveBus) routes frames to the drives and checks the heartbeat.
#pragma once

#include "hf_can_codec.h"

#include "hfplant/plant.hpp"
#include "hfplant/vessel_file.hpp"

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace hfapp
{

/// Tolerances and timing of the emulated drives. Times are simulated seconds.
struct DriveConfig {
    /// No valid command for this long: the drive ramps to zero and reports NO_COMMAND. > 0.
    double watchdog_s = 1.5;
    /// No valid heartbeat for this long, after a first one was seen: the same ramp, with
    /// HEARTBEAT_LOST in DrvStatus. 0 = not checked; otherwise > 0.
    double heartbeat_timeout_s = 1.5;
    /// Time a thruster's full rating takes to ramp to zero, s (> 0): the ramp rate is
    /// max(max_fwd_N, max_rev_N) / ramp_time_s.
    double ramp_time_s = 1.0;
    /// Counter tolerance of the commands and the heartbeat: frames that may be missing between
    /// two accepted ones (0..14; 0 = every step +1).
    uint8_t max_lost = 1;
    /// Consecutive repeats of one counter value accepted (0 = none: a replayed frame is refused).
    uint8_t max_repeat = 0;
    /// DrvStatus period, s, > 0 (docs/can.md: 1 Hz).
    double status_period_s = 1.0;
};

/// After a timeout (no valid frame of that identifier for the timeout or longer): forget the
/// sequence so that `counter` is taken as the new reference (AUTOSAR E2E after a timeout),
/// unless it is `last_accepted`, the counter of the last accepted frame (a replay of the last
/// frame is then checked, and refused, as before) or nothing was synchronised yet. Returns
/// true when the sequence was reset. Called after the frame's CRC has checked.
bool resync(hf_can_seq_t *seq, uint8_t counter, uint8_t last_accepted);

/// Check a DriveConfig: empty when valid, else what is wrong ("watchdog_s must be > 0").
std::string check_drive_config(const DriveConfig &c);

/// Why a command (or heartbeat) frame was refused.
enum class Reject : int {
    Length = 0, ///< payload length not 8 (HF_CAN_E_DLC)
    Id,         ///< identifier not of the frame kind (HF_CAN_E_ID; not expected after routing)
    Crc,        ///< CRC byte wrong (HF_CAN_E_CRC)
    Range,      ///< a raw value outside the DBC range, a reserved mode (HF_CAN_E_RANGE)
    Limit,      ///< set point beyond the thruster's rating, angle outside its sector
    Repeat,     ///< counter repeated more often than max_repeat (HF_CAN_E_REPEAT)
    Sequence,   ///< counter jumped by more than max_lost + 1 (HF_CAN_E_SEQUENCE)
    Count       ///< number of reasons
};
/// Number of Reject reasons.
constexpr std::size_t kRejectCount = static_cast<std::size_t>(Reject::Count);
/// Lower-case name of a reason ("crc", "sequence", ...), as in the summary and JSON.
const char *reject_name(Reject r);

/// Counters of one drive (since construction).
struct DriveCounters {
    uint64_t accepted = 0;   ///< command frames accepted (with an Invalid set point included)
    uint64_t invalid_sp = 0; ///< accepted frames whose set point is Invalid (the drive stops)
    uint64_t lost = 0;       ///< command frames missing inside accepted counter steps
    std::array<uint64_t, kRejectCount> rejected{}; ///< refused frames, per Reject reason
    uint64_t watchdog_trips = 0; ///< ramps started (command watchdog or heartbeat loss)
    uint64_t resumes = 0;        ///< ramps ended by a valid command
    uint64_t resyncs = 0;        ///< counter sequences re-synchronised by the first frame after a
                                 ///< silence of watchdog_s or more
    uint64_t fb_sent = 0;        ///< ThrFb frames packed
    uint64_t status_sent = 0;    ///< DrvStatus frames packed
    /// Sum of rejected[].
    uint64_t rejected_total() const;
};

/// The linear ramp of a held set point to zero thrust (the drive watchdog, and the plant's
/// LCM command timeout). The held command's thrust T0 = k n|n| (n its shaft speed, 0 when
/// disabled or not finite), clamped to the rating [-max_rev_N, max_fwd_N], falls at
/// rate_N_s = max(max_fwd_N, max_rev_N) / ramp_time_s:
///   T(t) = sign(T0) max(0, |T0| - rate_N_s (t - t_start)),
/// so it reaches zero at t_start + |T0| / rate_N_s <= t_start + ramp_time_s. The angle keeps
/// the held command's. The shaft speed given to the plant is sign(T) sqrt(|T| / k).
class RampToZero
{
  public:
    /// A ramp for one thruster (cfg valid, as the vessel reader ensures; ramp_time_s > 0).
    RampToZero(const hfplant::ThrusterConfig &cfg, double ramp_time_s);
    /// Start ramping `held` at t_start_s.
    void start(const hfplant::ThrusterCommand &held, double t_start_s);
    /// The set point at t_s (>= t_start_s; earlier times give the start value).
    hfplant::ThrusterCommand at(double t_s) const;
    /// Thrust set point at t_s, N.
    double thrust_at(double t_s) const;
    /// Ramp rate, N/s.
    double rate_N_s() const
    {
        return rate_N_s_;
    }
    /// Held thrust the ramp started from, N (clamped to the rating).
    double thrust0_N() const
    {
        return thrust0_N_;
    }
    /// Time the ramp reaches zero, s.
    double zero_at_s() const
    {
        return t_start_s_ + std::abs(thrust0_N_) / rate_N_s_;
    }

  private:
    double k_N_s2_ = 1.0, max_fwd_N_ = 0.0, max_rev_N_ = 0.0, rate_N_s_ = 1.0;
    double thrust0_N_ = 0.0, angle_rad_ = 0.0, t_start_s_ = 0.0;
};

/// One emulated drive (thruster index 0..15).
class CanDrive
{
  public:
    /// cfg: the thruster (vessel file); dc must pass check_drive_config().
    CanDrive(uint8_t index, const hfplant::ThrusterConfig &cfg, const DriveConfig &dc);

    /// A ThrCmd frame for this drive received at t_s (non-decreasing). Checks, in order:
    /// unpack (length, identifier, CRC, DBC ranges), counter (tolerance; after a
    /// silence of watchdog_s or more the first frame re-synchronises the counter, resync()),
    /// the thruster's limits. HF_CAN_OK: the
    /// command is the drive's new set point (an Invalid set point stops the drive); else the
    /// frame is counted in rejected[reason], BAD_COMMAND and the E2E drive fault are set, and
    /// the previous valid command stays. A frame that passed the counter check but failed the
    /// limits has used its counter value (the next one is expected +1 from it).
    /// A single stray frame (a replay of an older one) costs no genuine frame: a jump is
    /// refused and, unlike a bare hf_can_seq_check(), the next frame continuing the old
    /// sequence is still accepted (the jumped-to sequence is accepted too, for a restarted
    /// sender).
    hf_can_status_t on_command(const hf_can_frame_t &f, double t_s);

    /// The thruster's set point at t_s (non-decreasing): the last valid command, or its ramp
    /// to zero once t_s >= the last valid command + watchdog_s or >= hb_expiry_s (the bus's
    /// heartbeat deadline; +inf when not checked). Before any valid command: zero thrust.
    hfplant::ThrusterCommand output(double t_s, double hb_expiry_s);

    /// ThrFb at the present state: reported speed, angle and thrust of `fb`, fault bits
    /// (fault_bits()), next counter. false (nothing packed) while the thruster's feedback is
    /// lost (FailureMode::FeedbackLost: the drive is silent on the bus).
    bool feedback_frame(const hfplant::ThrusterFeedback &fb, bool power_lost, hf_can_frame_t &out);
    /// DrvStatus at the present state (state, DC link 0 V when power is lost else n/a, fault
    /// bits, drive faults: E2E since the last status, HEARTBEAT_LOST, DC_UNDERVOLTAGE; the
    /// rejected total saturated at 255). Clears the E2E flag. false while silent (as above).
    bool status_frame(const hfplant::ThrusterFeedback &fb, bool power_lost, bool hb_lost,
                      hf_can_frame_t &out);

    /// HF_CAN_FAULT_* bits: the plant's FAILED, ANGLE_STUCK, SATURATED, BAD_COMMAND, the power
    /// group's POWER_LOST, the drive's BAD_COMMAND (last frame refused or Invalid) and
    /// NO_COMMAND (ramping or no command yet). Masked to HF_CAN_FAULT_MASK.
    uint8_t fault_bits(const hfplant::ThrusterFeedback &fb, bool power_lost) const;

    /// Counters.
    const DriveCounters &counters() const
    {
        return cnt_;
    }
    /// The last valid command as decoded (meaningful once has_command()).
    const hf_can_thr_cmd_t &last_command() const
    {
        return last_;
    }
    /// A valid command has been received.
    bool has_command() const
    {
        return has_cmd_;
    }
    /// Ramping (or ramped down) because of the watchdog or the heartbeat.
    bool timed_out() const
    {
        return ramping_;
    }
    /// The ramp in use (meaningful while timed_out()).
    const RampToZero &ramp() const
    {
        return ramp_;
    }
    /// Thruster index.
    uint8_t index() const
    {
        return index_;
    }

  private:
    hf_can_status_t check_counter(uint8_t counter);
    bool within_limits(const hf_can_thr_cmd_t &c) const;
    void count_reject(hf_can_status_t st);

    uint8_t index_;
    hfplant::ThrusterConfig cfg_;
    DriveConfig dc_;
    hf_can_seq_t seq_{};
    hf_can_seq_t saved_{}; ///< sequence state before the first refused jump
    bool have_saved_ = false;
    bool has_cmd_ = false;
    hf_can_thr_cmd_t last_{};
    hfplant::ThrusterCommand held_{0.0, 0.0, true};
    double last_cmd_t_s_ = 0.0;
    bool ramping_ = false;
    RampToZero ramp_;
    bool bad_last_ = false; ///< last frame refused or Invalid: BAD_COMMAND
    bool e2e_ = false;      ///< a frame refused since the last DrvStatus
    uint8_t fb_counter_ = 0, st_counter_ = 0;
    DriveCounters cnt_;
};

/// Bus-wide counters (frames that belong to no drive, the heartbeat).
struct BusCounters {
    uint64_t frames = 0;      ///< frames offered to receive()
    uint64_t foreign = 0;     ///< not a holdfast command or heartbeat identifier (ignored)
    uint64_t no_drive = 0;    ///< ThrCmd for a thruster index the vessel does not have
    uint64_t hb_accepted = 0; ///< valid heartbeats
    uint64_t hb_mismatch = 0; ///< valid heartbeats naming another thruster count (ignored)
    uint64_t hb_timeouts = 0; ///< heartbeat losses (after a first heartbeat)
    std::array<uint64_t, kRejectCount> hb_rejected{}; ///< refused heartbeats per reason
};

/// The drives of one vessel on one bus.
class CanDriveBus
{
  public:
    /// One drive per thruster (at most HF_CAN_MAX_THRUSTERS); dc must pass
    /// check_drive_config() (throws std::invalid_argument otherwise).
    CanDriveBus(const std::vector<hfplant::ThrusterConfig> &thrusters, const DriveConfig &dc);

    /// A frame from the bus at t_s (non-decreasing): ThrCmd to its drive, CtrlHeartbeat
    /// checked (unpack, counter, thruster count), anything else counted as foreign.
    void receive(const hf_can_frame_t &f, double t_s);
    /// The set points of every thruster at t_s into cmd[0..size()-1].
    void outputs(double t_s, hfplant::ThrusterCommand *cmd);
    /// Append the frames to send at t_s: ThrFb of every drive that answers and, when due
    /// (every status_period_s from the first call), its DrvStatus. fb: the plant's feedback of
    /// every thruster; power_lost_mask bit i: thruster i's power group is out.
    void transmit(double t_s, const hfplant::ThrusterFeedback *fb, uint32_t power_lost_mask,
                  std::vector<hf_can_frame_t> &out);
    /// The heartbeat is being checked and has not arrived for heartbeat_timeout_s at t_s.
    bool heartbeat_lost(double t_s) const;

    /// Number of drives.
    std::size_t size() const
    {
        return drives_.size();
    }
    /// Drive i (i < size()).
    const CanDrive &drive(std::size_t i) const
    {
        return drives_[i];
    }
    /// Bus counters.
    const BusCounters &counters() const
    {
        return cnt_;
    }

  private:
    double hb_expiry(double t_s);
    DriveConfig dc_;
    std::vector<CanDrive> drives_;
    hf_can_seq_t hb_seq_{};
    bool hb_seen_ = false;
    bool hb_lost_ = false;
    double hb_last_t_s_ = 0.0;
    uint8_t hb_last_counter_ = 0; ///< Counter of the last accepted heartbeat
    bool status_started_ = false;
    double next_status_t_s_ = 0.0;
    BusCounters cnt_;
};

} // namespace hfapp
