// Plant benchmark (protocol: tests/bench/README.md): cost of one plant step (one internal RK4
// step of the tanker 3 DOF / ROV 4 DOF model with thrusters and environment), with and without
// 2nd-order wave forces (Newman O(N), full double sum O(N^2)) at N = 50 and 100 components,
// and, as the check of the full N = 100 case, a 3-hour open-loop tanker run in Env-I timed as
// simulated seconds per wall second (target >= 2000x real time).
#include "hf_bench.h"

#include "hfplant/plant.hpp"
#include "hfplant/vessel_data.hpp"
#include "hfplant/waves.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

using namespace hfplant;

namespace
{

constexpr double kPi = 3.14159265358979323846;

struct Ctx {
    const char *vessel; // file name under config/vessels
    SecondOrder mode;
    int n;     // wave components
    double dt; // internal RK4 step = one call
    bool waves;
    std::unique_ptr<Plant> plant;
};

const VesselData &data(const char *v)
{
    static std::unique_ptr<VesselData> t, r;
    std::unique_ptr<VesselData> &p = (std::string(v) == "rov_ukwial") ? r : t;
    if (!p) {
        p = std::make_unique<VesselData>(
            load_vessel_data(std::string(HF_SOURCE_DIR) + "/config/vessels/" + v + ".toml"));
    }
    return *p;
}

// Env-I of [DP-tanker] (all "from" 180 deg), the vessel heading into it (psi = 180 deg).
Environment env_one(const Ctx &c)
{
    Environment e;
    e.current_speed_m_s = 1.1;
    e.current_from_rad = kPi;
    if (std::string(c.vessel) == "rov_ukwial") {
        e.current_speed_m_s = 0.3;
        e.current_from_rad = 135.0 * kPi / 180.0;
        return e;
    }
    e.wind_speed_m_s = 21.0;
    e.wind_from_rad = kPi;
    if (c.waves) {
        e.hs_m = 0.5;
        e.tp_s = 8.64;
        e.gamma = 1.0;
        e.wave_from_rad = kPi;
        e.wave_components = c.n;
        e.second_order = c.mode;
        e.first_order = true;
    }
    return e;
}

std::unique_ptr<Plant> build(const Ctx &c)
{
    Options o;
    o.internal_dt_s = c.dt;
    auto p = std::make_unique<Plant>(data(c.vessel), env_one(c), o);
    State s;
    s.psi_rad = std::string(c.vessel) == "rov_ukwial" ? 0.0 : kPi;
    p->set_state(s);
    // open loop: fixed commands, every shaft at 0.5 rev/s (angles 0)
    std::vector<ThrusterCommand> cmd(p->thruster_count());
    for (std::size_t i = 0; i < cmd.size(); ++i) {
        cmd[i].shaft_rps = 0.5;
    }
    p->set_thruster_commands(cmd.data(), cmd.size());
    return p;
}

int setup(void *ctx)
{
    Ctx &c = *static_cast<Ctx *>(ctx);
    try {
        if (!c.plant) {
            c.plant = build(c);
        }
    } catch (const Error &e) {
        std::fprintf(stderr, "bench_plant: %s\n", e.what());
        return 1;
    }
    return 0;
}

void run(void *ctx, uint32_t i)
{
    (void)i;
    Ctx &c = *static_cast<Ctx *>(ctx);
    c.plant->step(c.dt);
    hf_bench_consume(c.plant->state().x_m);
}

// One call = 3 simulated hours of open loop (21600 steps of the 0.5 s control period) on the
// plant built in setup(), continuing from where the previous call stopped: ns/call is the wall
// time of a 3-hour run, so its target 10800 s / 2000 = 5.4e9 ns is the issue's ">= 2000x
// faster than real time".
void run_3h(void *ctx, uint32_t i)
{
    (void)i;
    Ctx &c = *static_cast<Ctx *>(ctx);
    for (int k = 0; k < 21600; ++k) {
        c.plant->step(0.5);
    }
    hf_bench_consume(c.plant->state().x_m);
}

// Check: a fresh plant, 3 hours of open loop, timed. Passes if the state stays finite and, for
// the cases with a real-time target, the run is >= 2000x faster than real time.
int check_3h(void *ctx, char *note, size_t cap)
{
    const Ctx &c = *static_cast<Ctx *>(ctx);
    std::unique_ptr<Plant> p;
    try {
        p = build(c);
    } catch (const Error &e) {
        std::snprintf(note, cap, "%s", e.what());
        return 1;
    }
    const double T = 3.0 * 3600.0, ctrl = 0.5;
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    for (double t = 0.0; t < T - 1e-9; t += ctrl) {
        p->step(ctrl);
    }
    const std::clock_t c1 = std::clock();
    const auto t1 = std::chrono::steady_clock::now();
    const double wall = std::chrono::duration<double>(t1 - t0).count();
    const double cpu = static_cast<double>(c1 - c0) / CLOCKS_PER_SEC;
    const State s = p->state();
    const bool finite = std::isfinite(s.x_m) && std::isfinite(s.y_m) && std::isfinite(s.psi_rad);
    // judged on CPU time: the wall clock also counts other processes on a shared machine
    const double x = T / std::max(cpu, 1e-9);
    std::snprintf(note, cap,
                  "3 h open loop: %.2f s CPU = %.0fx real time (%.2f s wall = %.0fx), h %.3g s",
                  cpu, x, wall, T / wall, c.dt);
    if (!finite) {
        return 1;
    }
    return (c.mode == SecondOrder::Full && c.n == 100 && x < 2000.0) ? 1 : 0;
}

// Check for the wave cases: the incremental 2nd-order sum against the direct double sum of
// eq. 13 (cos/sin of every pair) after 10^4 samples.
int check_drift(void *ctx, char *note, size_t cap)
{
    const Ctx &c = *static_cast<Ctx *>(ctx);
    const Environment e = env_one(c);
    const auto comps = discretise(e);
    SlowDrift sd(comps, data(c.vessel).drift, c.mode, 0.5 * c.dt);
    double err = 0.0, scale = 0.0;
    for (int g = 0; g <= 10000; ++g) {
        const auto v = sd.evaluate(0.5 * c.dt * g);
        if (g % 2500 == 0) {
            const auto r = sd.evaluate_direct(0.5 * c.dt * g);
            err = std::max(err, std::fabs(v[0] - r[0]));
            scale = std::max(scale, std::fabs(r[0]));
        }
    }
    char buf[160];
    const int rc = check_3h(ctx, buf, sizeof buf);
    std::snprintf(note, cap, "eq.13 incremental vs direct: max|dX| %.1e of %.2e N; %s", err, scale,
                  buf);
    return (err <= 1e-9 * scale + 1e-9 && rc == 0) ? 0 : 1;
}

Ctx calm{"shuttle_tanker", SecondOrder::None, 0, 0.1, false, nullptr};
Ctx wf50{"shuttle_tanker", SecondOrder::None, 50, 0.1, true, nullptr};
Ctx wf100{"shuttle_tanker", SecondOrder::None, 100, 0.1, true, nullptr};
Ctx nw50{"shuttle_tanker", SecondOrder::Newman, 50, 0.1, true, nullptr};
Ctx nw100{"shuttle_tanker", SecondOrder::Newman, 100, 0.1, true, nullptr};
Ctx fu50{"shuttle_tanker", SecondOrder::Full, 50, 0.1, true, nullptr};
Ctx fu100{"shuttle_tanker", SecondOrder::Full, 100, 0.1, true, nullptr};
Ctx fu100h{"shuttle_tanker", SecondOrder::Full, 100, 0.05, true, nullptr};
Ctx run100{"shuttle_tanker", SecondOrder::Full, 100, 0.1, true, nullptr};
Ctx rov{"rov_ukwial", SecondOrder::None, 0, 0.02, false, nullptr};

// 2000x real time at 0.1 s per step = 50 us per step; at 0.05 s: 25 us.
const hf_bench_case_t cases[] = {
    {"plant.tanker.step_calm",
     "tanker 3 DOF, current + wind, no waves, RK4 h = 0.1 s",
     setup,
     run,
     check_3h,
     &calm,
     {{NULL, HF_BENCH_TARGET_ABS_MAX, HF_BENCH_METRIC_NS, 50000.0}}},
    {"plant.tanker.step_wf50",
     "Env-I waves N = 50, 1st order only (no 2nd-order force), h = 0.1 s",
     setup,
     run,
     check_3h,
     &wf50,
     {{"plant.tanker.step_calm", HF_BENCH_TARGET_NONE, HF_BENCH_METRIC_NS, 0}}},
    {"plant.tanker.step_wf100",
     "Env-I waves N = 100, 1st order only (no 2nd-order force), h = 0.1 s",
     setup,
     run,
     check_3h,
     &wf100,
     {{"plant.tanker.step_calm", HF_BENCH_TARGET_NONE, HF_BENCH_METRIC_NS, 0}}},
    {"plant.tanker.step_newman50",
     "Env-I, 2nd order Newman, N = 50, h = 0.1 s",
     setup,
     run,
     check_drift,
     &nw50,
     {{"plant.tanker.step_calm", HF_BENCH_TARGET_NONE, HF_BENCH_METRIC_NS, 0}}},
    {"plant.tanker.step_newman100",
     "Env-I, 2nd order Newman, N = 100, h = 0.1 s",
     setup,
     run,
     check_drift,
     &nw100,
     {{"plant.tanker.step_calm", HF_BENCH_TARGET_NONE, HF_BENCH_METRIC_NS, 0}}},
    {"plant.tanker.step_full50",
     "Env-I, 2nd order full sum, N = 50 (1225 pairs), h = 0.1 s",
     setup,
     run,
     check_drift,
     &fu50,
     {{"plant.tanker.step_calm", HF_BENCH_TARGET_NONE, HF_BENCH_METRIC_NS, 0}}},
    {"plant.tanker.step_full100",
     "Env-I, 2nd order full sum, N = 100 (4950 pairs), h = 0.1 s",
     setup,
     run,
     check_drift,
     &fu100,
     {{NULL, HF_BENCH_TARGET_ABS_MAX, HF_BENCH_METRIC_NS, 50000.0},
      {"plant.tanker.step_calm", HF_BENCH_TARGET_NONE, HF_BENCH_METRIC_NS, 0}}},
    {"plant.tanker.step_full100_h005",
     "as step_full100 with h = 0.05 s",
     setup,
     run,
     check_drift,
     &fu100h,
     {{NULL, HF_BENCH_TARGET_ABS_MAX, HF_BENCH_METRIC_NS, 25000.0}}},
    {"plant.tanker.run3h_full100",
     "one call = 3 h open loop, Env-I, full 2nd order N = 100, h = 0.1 s, 0.5 s control period",
     setup,
     run_3h,
     check_3h,
     &run100,
     {{NULL, HF_BENCH_TARGET_ABS_MAX, HF_BENCH_METRIC_NS, 10800.0e9 / 2000.0}}},
    {"plant.rov.step",
     "ROV 4 DOF, 0.3 m/s current, RK4 h = 0.02 s",
     setup,
     run,
     check_3h,
     &rov,
     {{NULL, HF_BENCH_TARGET_NONE, HF_BENCH_METRIC_NS, 0}}},
};

} // namespace

HF_BENCH_MAIN(cases)
