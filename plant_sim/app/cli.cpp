#include "cli.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace hfapp
{

const char *usage()
{
    return "usage: hf-plant --scenario FILE [--lockstep] [--duration S] [--csv FILE]\n"
           "                [--open-loop] [--lcm-url URL] [--reply-timeout S]\n"
           "                [--cmd-timeout S] [--drop-meas F] [--ramp-time S]\n"
           "                [--can IFACE [--can-watchdog S] [--can-counter-tolerance N]\n"
           "                 [--can-repeat-tolerance N] [--can-heartbeat-timeout S]\n"
           "                 [--can-fd]]\n"
           "                [--summary-json FILE] [--max-missed N] [--quiet]\n"
           "  --scenario FILE     scenario file (config/scenarios/*.toml, docs/scenarios.md)\n"
           "  --lockstep          publish each measurement, wait for the command answering it\n"
           "                      (default: real time)\n"
           "  --duration S        simulated seconds (overrides the scenario)\n"
           "  --csv FILE          write ground truth (docs/scenarios.md, CSV columns)\n"
           "  --open-loop         no controller: zero or the scenario's [[thrust]] script;\n"
           "                      with --lockstep it runs as fast as possible\n"
           "  --lcm-url URL       LCM provider (default udpm://239.255.76.67:7667?ttl=0;\n"
           "                      memq:// for an in-process queue)\n"
           "  --reply-timeout S   lockstep wait for a command, wall-clock s (overrides the "
           "scenario)\n"
           "  --cmd-timeout S     no command for S simulated s (after a first one): every\n"
           "                      thruster ramps to zero (--ramp-time) until the next one\n"
           "  --drop-meas F       drop the fraction F (0 <= F < 1) of measurements at random\n"
           "                      (the scenario's seed); counted in the summary\n"
           "  --ramp-time S       ramp of a watchdog / command timeout: the rated thrust falls\n"
           "                      to zero in S s (default 1)\n"
           "  --can IFACE         thruster commands and feedback over CAN on IFACE (vcan0,\n"
           "                      can0; unix:NAME = test bus): emulated drives\n"
           "                      (docs/can-drives.md); HF_CMD is then only the lockstep tick\n"
           "  --can-watchdog S    drive watchdog, simulated s (default 3 measurement periods)\n"
           "  --can-counter-tolerance N  command frames that may be lost between two\n"
           "                      accepted ones, 0..14 (default 1)\n"
           "  --can-repeat-tolerance N   repeats of one counter accepted, 0..15 (default 0)\n"
           "  --can-heartbeat-timeout S  heartbeat loss (once one was seen), s; 0 = off\n"
           "  --can-fd            CAN FD frames (same 8-byte frames, bit-rate switch on; the\n"
           "                      interface needs MTU 72), as hf-controller --can-fd\n"
           "                      (default: the watchdog)\n"
           "  --summary-json FILE write the summary (with the CAN counters) as JSON\n"
           "  --max-missed N      lockstep: stop after N reply timeouts in a row (exit 3;\n"
           "                      default 10; 0 = never, e.g. while a controller restarts)\n"
           "  --quiet             print only the final summary\n";
}

namespace
{
bool positive_number(const char *s, double &out)
{
    char *end = nullptr;
    const double v = std::strtod(s, &end);
    if (end == s || *end != '\0' || !std::isfinite(v) || v <= 0.0) {
        return false;
    }
    out = v;
    return true;
}

bool number_in(const char *s, double lo, double hi_excl, double &out)
{
    char *end = nullptr;
    const double v = std::strtod(s, &end);
    if (end == s || *end != '\0' || !std::isfinite(v) || v < lo || v >= hi_excl) {
        return false;
    }
    out = v;
    return true;
}

bool integer_in(const char *s, long lo, long hi, int &out)
{
    char *end = nullptr;
    errno = 0;
    const long v = std::strtol(s, &end, 10);
    if (end == s || *end != '\0' || errno != 0 || v < lo || v > hi) {
        return false;
    }
    out = static_cast<int>(v);
    return true;
}
} // namespace

bool parse_cli(int argc, const char *const *argv, Options &out, std::string &err)
{
    out = Options{};
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const auto value = [&](const char *&v) {
            if (i + 1 >= argc) {
                err = "hf-plant: option '" + a + "' needs a value";
                return false;
            }
            v = argv[++i];
            return true;
        };
        const char *v = nullptr;
        if (a == "--scenario") {
            if (!value(v)) {
                return false;
            }
            out.scenario = v;
        } else if (a == "--lockstep") {
            out.lockstep = true;
        } else if (a == "--can-fd") {
            out.can_fd = true;
        } else if (a == "--open-loop") {
            out.open_loop = true;
        } else if (a == "--quiet") {
            out.quiet = true;
        } else if (a == "--help" || a == "-h") {
            out.help = true;
        } else if (a == "--duration" || a == "--reply-timeout" || a == "--cmd-timeout" ||
                   a == "--ramp-time" || a == "--can-watchdog") {
            if (!value(v)) {
                return false;
            }
            double d = 0.0;
            if (!positive_number(v, d)) {
                err = "hf-plant: option '" + a + "' must be a number > 0, got '" + v + "'";
                return false;
            }
            (a == "--duration"        ? out.duration_s
             : a == "--reply-timeout" ? out.reply_timeout_s
             : a == "--cmd-timeout"   ? out.cmd_timeout_s
             : a == "--ramp-time"     ? out.ramp_time_s
                                      : out.can_watchdog_s) = d;
        } else if (a == "--drop-meas" || a == "--can-heartbeat-timeout") {
            if (!value(v)) {
                return false;
            }
            const bool drop = a == "--drop-meas";
            double d = 0.0;
            if (!number_in(v, 0.0, drop ? 1.0 : HUGE_VAL, d)) {
                err = "hf-plant: option '" + a + "' must be a number " +
                      (drop ? "in [0, 1)" : ">= 0") + ", got '" + v + "'";
                return false;
            }
            (drop ? out.drop_meas : out.can_heartbeat_timeout_s) = d;
        } else if (a == "--max-missed") {
            if (!value(v)) {
                return false;
            }
            if (!integer_in(v, 0, 1000000000L, out.max_missed)) {
                err = "hf-plant: option '--max-missed' must be an integer >= 0, got '" +
                      std::string(v) + "'";
                return false;
            }
        } else if (a == "--can-counter-tolerance" || a == "--can-repeat-tolerance") {
            if (!value(v)) {
                return false;
            }
            const bool lost = a == "--can-counter-tolerance";
            int n = 0;
            if (!integer_in(v, 0, lost ? 14 : 15, n)) {
                err = "hf-plant: option '" + a + "' must be an integer 0.." + (lost ? "14" : "15") +
                      ", got '" + v + "'";
                return false;
            }
            (lost ? out.can_counter_tolerance : out.can_repeat_tolerance) = n;
        } else if (a == "--can" || a == "--summary-json") {
            if (!value(v)) {
                return false;
            }
            if (*v == '\0') {
                err = "hf-plant: option '" + a + "' needs a non-empty value";
                return false;
            }
            (a == "--can" ? out.can_iface : out.summary_json) = v;
        } else if (a == "--csv") {
            if (!value(v)) {
                return false;
            }
            out.csv = v;
        } else if (a == "--lcm-url") {
            if (!value(v)) {
                return false;
            }
            out.lcm_url = v;
        } else {
            err = "hf-plant: unknown option '" + a + "' (see --help)";
            return false;
        }
    }
    if (!out.help && out.scenario.empty()) {
        err = "hf-plant: --scenario FILE is required (see --help)";
        return false;
    }
    if (out.help) {
        return true;
    }
    const bool can_opt = out.can_watchdog_s > 0.0 || out.can_counter_tolerance != 1 ||
                         out.can_repeat_tolerance != 0 || out.can_heartbeat_timeout_s >= 0.0 ||
                         out.can_fd;
    if (can_opt && out.can_iface.empty()) {
        err = "hf-plant: the --can-* options need --can IFACE";
        return false;
    }
    if (!out.can_iface.empty() && out.open_loop) {
        err = "hf-plant: --can and --open-loop exclude each other (open loop has no controller)";
        return false;
    }
    if (out.cmd_timeout_s > 0.0 && (out.open_loop || !out.can_iface.empty())) {
        err = "hf-plant: --cmd-timeout is for LCM commands (with --can the drives' watchdog, "
              "--can-watchdog, does it; open loop has no commands)";
        return false;
    }
    return true;
}

} // namespace hfapp
