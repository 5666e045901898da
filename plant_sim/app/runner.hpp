/// @file runner.hpp
/// The hf-plant run loop: the plant physics (hfplant::Plant) driven by a scenario, talking LCM
/// (docs/lcm.md) in real time or lockstep, writing ground truth to CSV (docs/scenarios.md).
/// The parts live in their own units: lcm_io (messages), lockstep (command matching), faults
/// (failure schedule), csv_writer (CSV); this one owns the loop, the summary and exit codes.
#pragma once

#include "cli.hpp"
#include "csv_writer.hpp"
#include "lcm_io.hpp"
#include "lockstep.hpp"
#include "run_stats.hpp"
#include "scenario.hpp"

#include <cstdio>
#include <memory>

namespace hfapp
{

/// Exit codes of hf-plant.
enum ExitCode : int {
    kExitOk = 0,           ///< run completed (missed replies, if any, are in the summary)
    kExitSetup = 1,        ///< bad scenario/vessel file, LCM or CSV could not be opened
    kExitUsage = 2,        ///< bad command line
    kExitNoController = 3, ///< lockstep: kMaxConsecutiveMissed timeouts in a row
    kExitInterrupted = 130 ///< SIGINT / SIGTERM (summary still printed, CSV flushed)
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

/// Human-readable summary of a run.
void print_summary(std::FILE *out, const Scenario &sc, const Options &opt, const RunStats &st);

/// Exit code for a finished run.
int exit_code(const RunStats &st);

} // namespace hfapp
