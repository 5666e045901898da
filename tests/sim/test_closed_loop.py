#!/usr/bin/env python3
"""Closed-loop scenario tests: hf-plant + hf-controller over LCM through tools/sim, one CTest
test per scenario, plus comparisons between two runs' summaries.

usage:
  test_closed_loop.py run BUILD OUTROOT SCENARIO.toml [tools/sim options...]
  test_closed_loop.py compare radius|xte OUTROOT BASE_NAME CASE_NAME

`run` runs tools/sim on one scenario into OUTROOT/<scenario>/ and checks, from summary.json
(docs/run-summary.md):
  - the run finished (plant exit 0, the simulated time asked for), the controller stopped
    cleanly on SIGTERM (exit 0);
  - every lockstep reply on time (no missed, late, unmatched or wrong-size command);
  - no command ever non-finite or outside a thruster's rating (thrust range, angle range);
  - DP: the BLS stayed inside the 50 m watch circle over the statistics window, whenever the
    thrusters left can physically hold the mean environment load (tools/hfsim/capacity.py, a
    linear program independent of the holdfast allocators: capacity ratio >= 1);
  - each mid-run thruster loss: the first command after the plant reported it (HF_THR_FB)
    has the lost thrusters at zero, that tick's HF_STATUS no longer counts them available,
    it is the earliest tick that can know (1 measurement period after the loss), and no other
    thruster's commanded shaft speed steps beyond its rate limit within 5 ticks of it;
  - track: the track was completed (every waypoint reached within the acceptance radius).
`compare radius`: CASE's BLS radius <= 1.5 x BASE's (worst single failure vs all thrusters).
`compare xte`: CASE's cross-track RMS <= 1.5 x BASE's (thruster 3 failed vs healthy ROV).
Every figure checked is printed.
"""
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


class Check:
    def __init__(self):
        self.fails = 0

    def __call__(self, cond, what):
        print(("ok   " if cond else "FAIL ") + what)
        self.fails += 0 if cond else 1
        return cond


def load(outroot, name):
    with open(os.path.join(outroot, name, "summary.json")) as f:
        return json.load(f)


def case_run(ck, build, outroot, scenario, opts):
    name = os.path.splitext(os.path.basename(scenario))[0]
    out = os.path.join(outroot, name)
    cmd = [os.path.join(ROOT, "tools/sim"), scenario, "--build", build, "--out", out,
           "--quiet"] + opts
    print("$ " + " ".join(cmd), flush=True)
    p = subprocess.run(cmd, text=True, capture_output=True, timeout=1800)
    print(p.stdout + p.stderr)
    if not ck(os.path.isfile(os.path.join(out, "summary.json")), "summary.json written"):
        return
    s = load(outroot, name)
    if "--no-report" in opts:
        print(f"plots and report.md of this run: PYTHONPATH={ROOT}/tools:{build}/python "
              f"{sys.executable} -m hfsim.report {out} {scenario}")
    pl = s["plant"]
    want = None
    if "--duration" in opts:
        want = float(opts[opts.index("--duration") + 1])
    ck(pl.get("exit_code") == 0 and (want is None or abs(s["sim_s"] - want) < 1e-6),
       f"run finished: plant exit {pl.get('exit_code')}, simulated {s['sim_s']} s")
    ck(s["controller_exit_code"] == 0, f"controller exit {s['controller_exit_code']} on SIGTERM")
    ck(s["lockstep_on_time"],
       f"every reply on time: missed {pl.get('missed')}, late {pl.get('late')}, unmatched "
       f"{pl.get('unmatched')}, wrong size {pl.get('wrong_size')}, max wait {pl.get('reply_wait_max_ms')} ms")
    c = s["checks"]
    ck(c.get("commands", 0) >= pl.get("commands_received", 1),
       f"every command checked: {c.get('commands')} logged, {pl.get('commands_received')} received "
       f"by the plant (kernel receive-buffer drops {s.get('udp_stats', {}).get('RcvbufErrors')})")
    ck(c.get("nonfinite_commands") == 0, f"non-finite commands: {c.get('nonfinite_commands')}")
    ck(c.get("out_of_rating_commands") == 0,
       f"commands outside a rating: {c.get('out_of_rating_commands')} (largest fraction per "
       f"thruster {[round(x, 3) for x in c.get('max_thrust_fraction', [])]})")
    ck(pl.get("bad_set_points") == 0, f"bad set points at the plant: {pl.get('bad_set_points')}")
    st = s["statistics"]
    if s["mode"] == "dp":
        ok = ck("bls_max_distance_m" in st, f"statistics computed ({st.get('error', 'ok')})")
        hold = st.get("holding", {})
        if ok and not hold.get("holdable", True):
            print(f"note: not physically holdable (capacity ratio {hold['capacity_ratio']:.2f} for "
                  f"the load {hold['env_load_body']} with thrusters {hold['failed_index']} failed): "
                  "the watch circle is not required")
        elif ok:
            print(f"holding: environment load {[round(x / 1e3, 1) for x in hold.get('env_load_body', [])]} "
                  f"kN/kN m, capacity ratio {hold.get('capacity_ratio', float('nan')):.2f}")
            ck(st["inside_watch_circle"],
               f"BLS inside the 50 m watch circle: max distance {st['bls_max_distance_m']:.2f} m, "
               f"radius {st['bls_radius_m']:.2f} m, window {st['t_first_s']:.0f}-{st['t_last_s']:.0f} s")
    else:
        ok = ck("completed" in st, f"statistics computed ({st.get('error', 'ok')})")
        if ok:
            ck(st["completed"],
               f"track completed: {st['legs_completed']}/{st['legs_total']} legs, time "
               f"{st['time_to_complete_s']} s, XTE RMS {st['xte_rms_m']:.3f} m, max {st['xte_max_m']:.3f} m")
    for ev in c.get("mid_run_losses", []):
        ck(not ev.get("error"), f"loss at {ev['at_s']} s seen in the feedback ({ev.get('error', 'ok')})")
        ck(ev.get("failed_thrusters_zero_in_first_cmd") is True,
           f"loss at {ev['at_s']} s: lost thrusters {ev['thruster_index']} at zero in command seq "
           f"{ev.get('first_cmd_seq')}")
        ck(ev.get("reaction_ticks") == 1,
           f"re-allocated on the first tick that can know: {ev.get('reaction_ticks')} period(s) after")
        ck(ev.get("status_excludes_failed") is True, "that tick's HF_STATUS excludes them")
        r = ev.get("max_rpm_step_over_rate_limit_near_loss")
        ck(r is not None and r <= 1.0 + 1e-6,
           f"largest commanded speed step of the others near the loss: {r} x rate limit (<= 1)")


def case_compare(ck, kind, outroot, base, case):
    a, b = load(outroot, base), load(outroot, case)
    if kind == "radius":
        ra, rb = a["statistics"]["bls_radius_m"], b["statistics"]["bls_radius_m"]
        ck(rb <= 1.5 * ra, f"{case} BLS radius {rb:.2f} m <= 1.5 x {base}'s {ra:.2f} m "
           f"(ratio {rb / ra:.2f})")
    elif kind == "xte":
        ra, rb = a["statistics"]["xte_rms_m"], b["statistics"]["xte_rms_m"]
        ck(a["statistics"]["completed"] and b["statistics"]["completed"], "both tracks completed")
        ck(rb <= 1.5 * ra, f"{case} cross-track RMS {rb:.3f} m <= 1.5 x {base}'s {ra:.3f} m "
           f"(ratio {rb / ra:.2f})")
    else:
        ck(False, f"unknown comparison {kind}")


def main(argv):
    ck = Check()
    if len(argv) >= 5 and argv[1] == "run":
        case_run(ck, os.path.abspath(argv[2]), os.path.abspath(argv[3]), os.path.abspath(argv[4]),
                 argv[5:])
    elif len(argv) == 6 and argv[1] == "compare":
        case_compare(ck, argv[2], os.path.abspath(argv[3]), argv[4], argv[5])
    else:
        print(__doc__)
        return 2
    print(f"{ck.fails} failures")
    return 1 if ck.fails else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
