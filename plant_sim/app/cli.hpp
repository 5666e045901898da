/// @file cli.hpp
/// Command line of hf-plant:
///   hf-plant --scenario FILE [--lockstep] [--duration S] [--csv FILE] [--open-loop]
///            [--lcm-url URL] [--reply-timeout S] [--cmd-timeout S] [--drop-meas FRACTION]
///            [--ramp-time S] [--can IFACE [--can-watchdog S] [--can-counter-tolerance N]
///            [--can-repeat-tolerance N] [--can-heartbeat-timeout S] [--can-fd]]
///            [--summary-json FILE]
///            [--max-missed N] [--quiet] [--help]
#pragma once

#include <string>

#include "hf_lcm_channels.h"

namespace hfapp
{

/// Default LCM URL: UDP multicast with ttl=0, so nothing leaves this machine.
constexpr const char *kDefaultLcmUrl = HF_LCM_DEFAULT_URL;

/// Parsed options. NaN-free: numeric options are validated (finite, > 0).
struct Options {
    std::string scenario;     ///< --scenario FILE (required)
    bool lockstep = false;    ///< --lockstep: wait for the command answering each measurement
    bool open_loop = false;   ///< --open-loop: no controller; zero or scripted thrust
    double duration_s = -1.0; ///< --duration S: overrides the scenario's (> 0); -1 = not given
    std::string csv;          ///< --csv FILE: ground truth per measurement period
    std::string lcm_url = kDefaultLcmUrl; ///< --lcm-url URL
    double reply_timeout_s = -1.0; ///< --reply-timeout S: overrides the scenario's; -1 = not given
    bool quiet = false;            ///< --quiet: only the final summary
    bool help = false;             ///< --help
    /// --cmd-timeout S: no command for S simulated seconds (after a first one) ramps every
    /// thruster to zero until the next command (LCM commands only); -1 = off.
    double cmd_timeout_s = -1.0;
    /// --drop-meas FRACTION: measurements not published, at random (scenario seed), 0..<1.
    double drop_meas = 0.0;
    /// --ramp-time S: rated thrust to zero in S s for the drive watchdog and --cmd-timeout.
    double ramp_time_s = 1.0;
    std::string can_iface; ///< --can IFACE: thruster commands and feedback over CAN
    /// --can-watchdog S: drive watchdog, simulated s; -1 = 3 measurement periods.
    double can_watchdog_s = -1.0;
    int can_counter_tolerance = 1; ///< --can-counter-tolerance N: frames that may be lost, 0..14
    int can_repeat_tolerance = 0;  ///< --can-repeat-tolerance N: repeats accepted, 0..15
    /// --can-heartbeat-timeout S: heartbeat loss after a first heartbeat, s; 0 = off;
    /// -1 = the watchdog time.
    double can_heartbeat_timeout_s = -1.0;
    bool can_fd = false;      ///< --can-fd: CAN FD frames (bit-rate switch on), docs/can.md
    std::string summary_json; ///< --summary-json FILE: the summary as JSON
    /// --max-missed N: lockstep stops after N consecutive reply timeouts (exit 3); 0 = never.
    int max_missed = 10;
};

/// Parse argv. Returns false with err set ("hf-plant: unknown option '--x'", "... needs a
/// value", "... must be a number > 0") on any problem; unknown flags are refused.
bool parse_cli(int argc, const char *const *argv, Options &out, std::string &err);

/// Usage text.
const char *usage();

} // namespace hfapp
