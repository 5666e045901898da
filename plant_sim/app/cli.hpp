/// @file cli.hpp
/// Command line of hf-plant:
///   hf-plant --scenario FILE [--lockstep] [--duration S] [--csv FILE] [--open-loop]
///            [--lcm-url URL] [--reply-timeout S] [--quiet] [--help]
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
};

/// Parse argv. Returns false with err set ("hf-plant: unknown option '--x'", "... needs a
/// value", "... must be a number > 0") on any problem; unknown flags are refused.
bool parse_cli(int argc, const char *const *argv, Options &out, std::string &err);

/// Usage text.
const char *usage();

} // namespace hfapp
