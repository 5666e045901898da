#include "cli.hpp"

#include <cmath>
#include <cstdlib>
#include <cstring>

namespace hfapp
{

const char *usage()
{
    return "usage: hf-plant --scenario FILE [--lockstep] [--duration S] [--csv FILE]\n"
           "                [--open-loop] [--lcm-url URL] [--reply-timeout S] [--quiet]\n"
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
        } else if (a == "--open-loop") {
            out.open_loop = true;
        } else if (a == "--quiet") {
            out.quiet = true;
        } else if (a == "--help" || a == "-h") {
            out.help = true;
        } else if (a == "--duration" || a == "--reply-timeout") {
            if (!value(v)) {
                return false;
            }
            double d = 0.0;
            if (!positive_number(v, d)) {
                err = "hf-plant: option '" + a + "' must be a number > 0, got '" + v + "'";
                return false;
            }
            (a == "--duration" ? out.duration_s : out.reply_timeout_s) = d;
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
    return true;
}

} // namespace hfapp
