/// @file runner.hpp
/// The hf-plant run loop: the plant physics (hfplant::Plant) driven by a scenario, talking LCM
/// (docs/lcm.md) in real time or lockstep, writing ground truth to CSV (docs/scenarios.md).
#pragma once

#include "cli.hpp"
#include "hf_lcm_channels.h"
#include "scenario.hpp"

#include <cstdint>
#include <cstdio>
#include <memory>

namespace hfapp
{

/// LCM channels of holdfast (docs/lcm.md; defined once in lcm_types/hf_lcm_channels.h).
constexpr const char *kChanMeas = HF_LCM_CHAN_MEAS;
constexpr const char *kChanCmd = HF_LCM_CHAN_CMD;
constexpr const char *kChanFeedback = HF_LCM_CHAN_FEEDBACK;
constexpr const char *kChanStatus = HF_LCM_CHAN_STATUS;
constexpr const char *kChanSetpoint = HF_LCM_CHAN_SETPOINT;
constexpr const char *kChanWaypoints = HF_LCM_CHAN_WAYPOINTS;
constexpr const char *kChanFault = HF_LCM_CHAN_FAULT;
constexpr const char *kChanTruth = HF_LCM_CHAN_TRUTH;

/// Lockstep gives up after this many consecutive measurements without a reply (exit code 3).
constexpr int kMaxConsecutiveMissed = 10;

/// Exit codes of hf-plant.
enum ExitCode : int {
    kExitOk = 0,           ///< run completed (missed replies, if any, are in the summary)
    kExitSetup = 1,        ///< bad scenario/vessel file, LCM or CSV could not be opened
    kExitUsage = 2,        ///< bad command line
    kExitNoController = 3, ///< lockstep: kMaxConsecutiveMissed timeouts in a row
    kExitInterrupted = 130 ///< SIGINT / SIGTERM (summary still printed, CSV flushed)
};

/// Counters and figures of one run (printed by print_summary).
struct RunStats {
    uint64_t measurements = 0;    ///< measurement_t published
    uint64_t cmds_received = 0;   ///< thruster_command_t received (any seq)
    uint64_t cmds_used = 0;       ///< commands applied to the plant
    uint64_t missed = 0;          ///< lockstep: measurements without a reply in time (timeouts)
                                  ///< real time: measurement periods without any new command
    uint64_t late = 0;            ///< commands answering an older measurement than the latest
    uint64_t unmatched = 0;       ///< lockstep: commands with seq -1 or from the future
    uint64_t bad_msgs = 0;        ///< commands with the wrong thruster count (ignored)
    uint64_t bad_commands = 0;    ///< per-thruster NaN/inf set points refused by the plant
    uint64_t faults_applied = 0;  ///< schedule + LCM
    uint64_t faults_rejected = 0; ///< LCM fault messages with invalid content
    int max_consecutive_missed = 0;
    double max_wait_ms = 0.0; ///< lockstep: longest wall-clock wait for a reply
    double sim_s = 0.0;       ///< simulated time reached
    double wall_s = 0.0;      ///< wall-clock duration of the loop
    /// Control-point error: DP = distance of the control point from the set point; track =
    /// distance from the track polyline. Over all measurement instants.
    double cp_err_max_m = 0.0, cp_err_mean_m = 0.0, cp_err_std_m = 0.0;
    bool aborted_no_controller = false;
    bool interrupted = false;
};

class RunnerImpl;

/// One run of one scenario. Construction builds the plant and opens LCM and the CSV file;
/// it throws std::runtime_error with a clear message on failure.
class Runner
{
  public:
    Runner(const Scenario &sc, const Options &opt);
    ~Runner();
    Runner(const Runner &) = delete;
    Runner &operator=(const Runner &) = delete;
    /// Run to the scenario's (or --duration) end, Ctrl-C, or lockstep abort.
    RunStats run();

  private:
    std::unique_ptr<RunnerImpl> impl_;
};

/// The CSV header line (without newline) for a vessel with n thrusters (docs/scenarios.md).
std::string csv_header(unsigned n_thrusters);

/// Human-readable summary of a run.
void print_summary(std::FILE *out, const Scenario &sc, const Options &opt, const RunStats &st);

/// Exit code for a finished run.
int exit_code(const RunStats &st);

} // namespace hfapp
