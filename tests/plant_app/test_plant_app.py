#!/usr/bin/env python3
"""End-to-end tests of the hf-plant executable (one CTest test per case):

  cli           unknown flags and bad values are refused (exit 2), --help works
  bad_scenario  a bad scenario file is refused with file:line: field (exit 1)
  open_loop     --open-loop --lockstep writes the documented CSV; physics invariants hold
  wind_gust     the scenario's gust keys reach the plant (a gusting wind load; steady without)
  realtime      without --lockstep a run is paced by the wall clock (never ahead of it)
  realtime_closed_loop  the same controller in real time: pacing, missed and late counts
  lockstep      lockstep over UDP multicast in a private network namespace against
                fake_controller.py: matching, a timeout, a late reply, LCM fault injection
  timeout       lockstep with no controller: the timeout is reported, exit 3

usage: test_plant_app.py HF_PLANT CASE   (PYTHONPATH must hold the generated holdfast types)
Network: the lockstep cases run inside `unshare -n` (a new, empty network namespace with only
loopback), so no packet can leave the machine; the LCM URL also has ttl=0.

No check depends on how fast this machine is: the summary's numbers are parsed (not its
spacing), real-time runs are checked by counts and by "never ahead of the wall clock" (a lower
bound that load cannot break), and lockstep runs use a reply timeout far above any reply time,
so the one timeout the fake controller provokes (it never answers seq 5 in time) is the only one.
"""
import csv
import math
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
URL = "udpm://239.255.76.67:7667?ttl=0"
NETNS_SETUP = "ip link set lo up && ip link set lo multicast on && ip route add 239.0.0.0/8 dev lo"

# The CSV columns documented in docs/scenarios.md (n = number of thrusters).
BASE_COLUMNS = ("t_s,x_m,y_m,psi_rad,u_m_s,v_m_s,r_rad_s,z_m,cp_x_m,cp_y_m,cp_err_m,"
                "X_wind_N,Y_wind_N,N_wind_Nm,X_current_N,Y_current_N,N_current_Nm,"
                "X_wave2_N,Y_wave2_N,N_wave2_Nm,X_thrust_N,Y_thrust_N,N_thrust_Nm,"
                "wf_surge_m,wf_sway_m,wf_yaw_rad").split(",")


def columns(n):
    cols = list(BASE_COLUMNS)
    for q in ("thrust_N", "angle_rad", "rpm", "faults"):
        cols += [f"thr{i}_{q}" for i in range(n)]
    return cols


class Check:
    def __init__(self):
        self.fails = 0

    def __call__(self, cond, what):
        print(("ok   " if cond else "FAIL ") + what)
        if not cond:
            self.fails += 1
        return cond


def run(args, timeout=120, **kw):
    p = subprocess.run(args, capture_output=True, text=True, timeout=timeout, **kw)
    print(f"$ {' '.join(args)}\n  exit {p.returncode}")
    for line in (p.stdout + p.stderr).splitlines()[:40]:
        print("  | " + line)
    return p


def summary_numbers(text):
    """The hf-plant summary as numbers, whatever its spacing: {'measurements': 11, 'received': 9,
    ..., 'sim_s': 5.0, 'wall_s': 5.01, 'bad_set_points': 1, 'faults_applied': 2, ...}."""
    pats = {
        "sim_s": r"simulated\s+([\d.]+)\s*s\s+in",
        "wall_s": r"in\s+([\d.]+)\s*s\s+wall",
        "measurements": r"measurements\s+(\d+)",
        "received": r"received\s+(\d+)",
        "used": r"used\s+(\d+)",
        "missed": r"missed\s+(\d+)",
        "late": r"late\s+(\d+)",
        "unmatched": r"unmatched\s+(\d+)",
        "wrong_size": r"wrong\s+size\s+(\d+)",
        "bad_set_points": r"bad\s+set\s+points\s+(\d+)",
        "faults_applied": r"faults\s+applied\s+(\d+)",
        "faults_rejected": r"rejected\s+(\d+)",
    }
    out = {}
    for k, p in pats.items():
        m = re.search(p, text)
        if m:
            v = m.group(1)
            out[k] = float(v) if "." in v else int(v)
    return out


def in_netns(argv):
    """Re-run this script's case inside a private network namespace."""
    if os.environ.get("HF_IN_NETNS") == "1":
        return None
    env = dict(os.environ, HF_IN_NETNS="1")
    inner = NETNS_SETUP + " && exec " + " ".join(f"'{a}'" for a in [sys.executable] + argv)
    p = subprocess.run(["unshare", "-n", "sh", "-c", inner], env=env, timeout=300)
    return p.returncode


# ---- cases ------------------------------------------------------------------------------------
def case_cli(plant, ck):
    sc = os.path.join(ROOT, "config/scenarios/tanker_env1_all.toml")
    p = run([plant, "--scenario", sc, "--bogus"])
    ck(p.returncode == 2, "unknown flag: exit 2")
    ck("unknown option '--bogus'" in p.stderr, "unknown flag: named in the message")
    p = run([plant, "--lockstep"])
    ck(p.returncode == 2 and "--scenario FILE is required" in p.stderr, "missing --scenario")
    p = run([plant, "--scenario", sc, "--duration", "-3"])
    ck(p.returncode == 2 and "'--duration' must be a number > 0, got '-3'" in p.stderr,
       "negative duration refused")
    p = run([plant, "--scenario", sc, "--duration", "nan"])
    ck(p.returncode == 2 and "must be a number > 0" in p.stderr, "NaN duration refused")
    p = run([plant, "--scenario", sc, "--csv"])
    ck(p.returncode == 2 and "'--csv' needs a value" in p.stderr, "flag without value")
    p = run([plant, "--help"])
    ck(p.returncode == 0 and "--lockstep" in p.stdout and "--open-loop" in p.stdout, "--help")


def case_bad_scenario(plant, ck):
    with tempfile.TemporaryDirectory() as d:
        bad = os.path.join(d, "bad.toml")
        with open(os.path.join(ROOT, "config/scenarios/tanker_env2_all.toml")) as f:
            text = f.read()
        text = text.replace("[environment.wind]\nspeed_m_s", "[environment.wind]\nspeeed_m_s")
        line = text.splitlines().index("speeed_m_s = 21.0") + 1
        with open(bad, "w") as f:
            f.write(text.replace("../vessels/", os.path.join(ROOT, "config/vessels/")))
        p = run([plant, "--scenario", bad, "--open-loop", "--lockstep", "--lcm-url", "memq://"])
        ck(p.returncode == 1, "bad scenario: exit 1")
        want = f"hf-plant: {bad}:{line}: environment.wind.speeed_m_s: unknown key"
        ck(want in p.stderr, f"message '{want}'")
        p = run([plant, "--scenario", os.path.join(d, "missing.toml"), "--lcm-url", "memq://"])
        ck(p.returncode == 1 and "missing.toml" in p.stderr, "missing file named")


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(x) for x in r] for r in rows[1:]]


def case_open_loop(plant, ck):
    sc = os.path.join(HERE, "data/open_loop_main.toml")
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "truth.csv")
        p = run([plant, "--scenario", sc, "--open-loop", "--lockstep", "--lcm-url", "memq://",
                 "--csv", out])
        ck(p.returncode == 0, "open loop: exit 0")
        header, rows = read_csv(out)
    n = 6
    ck(header == columns(n), f"CSV header is the documented {len(columns(n))} columns")
    ck(len(rows) == 121, f"one row per measurement period: {len(rows)} rows for 60 s / 0.5 s + 1")
    col = {name: i for i, name in enumerate(header)}
    ck(all(len(r) == len(header) for r in rows), "every row complete")
    ck(all(math.isfinite(v) for r in rows for v in r), "every value finite")
    t = [r[col["t_s"]] for r in rows]
    ck(all(abs(t[k] - 0.5 * k) < 1e-9 for k in range(len(t))), "t_s = 0, 0.5, 1.0, ...")
    # zero thrust and calm water for the first 5 s: the vessel does not move
    still = [r for r in rows if r[col["t_s"]] <= 5.0]
    ck(max(abs(r[col["x_m"]]) + abs(r[col["y_m"]]) + abs(r[col["u_m_s"]]) for r in still) < 1e-9,
       "no thrust, no environment: at rest")
    # centre-line thrust in calm water: pure surge (symmetry), forward
    ck(max(abs(r[col["v_m_s"]]) + abs(r[col["r_rad_s"]]) + abs(r[col["y_m"]]) for r in rows) < 1e-6,
       "centre-line thrust: no sway, no yaw")
    u = [r[col["u_m_s"]] for r in rows]
    k40 = t.index(40.0)
    k5 = t.index(5.0)
    ck(all(u[k + 1] > u[k] for k in range(k5 + 1, k40)), "u grows while No.6 pushes")
    ck(rows[k40][col["x_m"]] > 0.0, "and the vessel moved ahead (x > 0)")
    # the thrust follows the 600 kN command with the first-order lag (time_const_s 6 s)
    thr = [r[col["thr5_thrust_N"]] for r in rows]
    ck(abs(thr[k40] - 600e3) < 0.05 * 600e3, f"No.6 thrust at 40 s {thr[k40]:.0f} N ~ 600 kN")
    ck(abs(rows[k40][col["X_thrust_N"]] - thr[k40]) < 1e-6 * 600e3 + 1.0,
       "X_thrust_N = No.6 thrust (on the axis, angle 0)")
    ck(all(abs(r[col[f"thr{i}_thrust_N"]]) < 1e-9 for r in rows for i in range(5)),
       "unscripted thrusters give no thrust")
    # No.6 fails at 40 s: flagged FAULT_FAILED (1) from then on, thrust decays to zero
    flags = [int(r[col["thr5_faults"]]) for r in rows]
    ck(all(f & 1 == 0 for f in flags[:k40]) and all(f & 1 for f in flags[k40:]),
       "FAULT_FAILED on No.6 exactly from 40 s")
    ck(abs(thr[-1]) < 0.2 * abs(thr[k40]), f"failed thrust decays: {thr[-1]:.0f} N at 60 s")
    ck(summary_numbers(p.stdout).get("faults_applied") == 1, "summary: 1 fault applied")


def case_wind_gust(plant, ck):
    """The scenario's gust keys reach the plant: with gust_spectrum = "npd" the wind load varies
    (about 2 I F, tens of kN on the tanker), with the default it is steady; same mean wind."""
    with open(os.path.join(ROOT, "config/scenarios/tanker_env1_all.toml")) as f:
        text = f.read().replace("../vessels/", os.path.join(ROOT, "config/vessels/"))
    gust = text.replace("[environment.wind]\n", "[environment.wind]\ngust_spectrum = \"npd\"\n"
                        "gust_transverse_ratio = 0.8\n")
    ck(gust != text, "scenario has an [environment.wind] table to add the gust to")
    stds = {}
    with tempfile.TemporaryDirectory() as d:
        for name, body in (("steady", text), ("npd", gust)):
            sc = os.path.join(d, name + ".toml")
            with open(sc, "w") as f:
                f.write(body)
            out = os.path.join(d, name + ".csv")
            p = run([plant, "--scenario", sc, "--open-loop", "--lockstep", "--lcm-url", "memq://",
                     "--duration", "900", "--csv", out])
            ck(p.returncode == 0, f"{name}: exit 0")
            header, rows = read_csv(out)
            col = {c: i for i, c in enumerate(header)}
            # 900 s: long enough for the NPD spectrum's minutes-long gusts; the freely
            # drifting vessel's own speed changes the apparent wind a little in both runs
            for q in ("X_wind_N", "Y_wind_N"):
                v = [r[col[q]] for r in rows]
                m = sum(v) / len(v)
                stds[(name, q)] = (m, math.sqrt(sum((x - m) ** 2 for x in v) / len(v)))
    (ms, ss), (mg, sg) = stds[("steady", "X_wind_N")], stds[("npd", "X_wind_N")]
    print(f"  X_wind_N mean/std steady {ms:.0f}/{ss:.0f} N, npd {mg:.0f}/{sg:.0f} N")
    ck(sg > 10e3, f"npd: surge wind load varies, std {sg:.0f} N > 10 kN")
    ck(sg > 5.0 * ss, f"npd std {sg:.0f} N > 5x the steady run's {ss:.0f} N")
    ck(abs(mg - ms) < 0.25 * abs(ms), f"same mean wind load within 25 %: {mg:.0f} vs {ms:.0f} N")
    ysg, yss = stds[("npd", "Y_wind_N")][1], stds[("steady", "Y_wind_N")][1]
    ck(ysg > 5.0 * max(yss, 1.0), f"transverse gust: sway wind load std {ysg:.0f} vs {yss:.0f} N")


def case_realtime(plant, ck):
    sc = os.path.join(HERE, "data/open_loop_main.toml")
    p = run([plant, "--scenario", sc, "--open-loop", "--duration", "1.5", "--lcm-url", "memq://"])
    ck(p.returncode == 0, "real time: exit 0")
    s = summary_numbers(p.stdout)
    ck("sim_s" in s and "wall_s" in s, "summary has simulated/wall time")
    ck(s.get("measurements") == 4, f"4 measurements (1.5 s / 0.5 s + 1): {s.get('measurements')}")
    if "sim_s" in s and "wall_s" in s:
        ck(abs(s["sim_s"] - 1.5) < 1e-6, f"simulated {s['sim_s']} s")
        # paced: the last sub-step waits for its deadline, so the run can never be shorter than
        # the simulated time (the summary rounds to 1 ms); a slow machine only makes it longer
        ck(s["wall_s"] >= 1.5 - 1e-3, f"never ahead of the wall clock: {s['wall_s']} s for 1.5 s")


def with_fake_controller(plant, ck, extra_args):
    """Run hf-plant on the lockstep test scenario against fake_controller.py; returns the
    plant's CompletedProcess, the controller's report and the CSV."""
    sc = os.path.join(HERE, "data/lockstep_tanker.toml")
    with tempfile.TemporaryDirectory() as d:
        report = os.path.join(d, "ctrl.txt")
        out = os.path.join(d, "truth.csv")
        ctrl = subprocess.Popen([sys.executable, os.path.join(HERE, "fake_controller.py"), URL,
                                 report], stdout=subprocess.PIPE, text=True)
        ck(ctrl.stdout.readline().strip() == "ready", "fake controller subscribed")
        p = run([plant, "--scenario", sc, "--lcm-url", URL, "--csv", out] + extra_args)
        try:
            ctrl.wait(timeout=30)
        except subprocess.TimeoutExpired:
            ctrl.kill()
        with open(report) as f:
            rep = dict(line.strip().split("=", 1) for line in f if "=" in line)
        print("controller report:", rep)
        header, rows = read_csv(out)
    return p, rep, header, rows


def case_realtime_closed_loop(plant, ck, argv):
    rc = in_netns(argv)
    if rc is not None:
        sys.exit(rc)
    p, rep, header, rows = with_fake_controller(plant, ck, [])
    ck(p.returncode == 0, "real time closed loop: exit 0")
    s = summary_numbers(p.stdout)
    ck(s.get("measurements") == 11, f"11 measurements (5 s / 0.5 s + 1): {s.get('measurements')}")
    ck(abs(s.get("sim_s", 0.0) - 5.0) < 1e-6, f"5 s simulated: {s.get('sim_s')}")
    ck(s.get("wall_s", 0.0) >= 5.0 - 1e-3, f"never ahead of the wall clock: {s.get('wall_s')} s")
    # Counts that hold however late the controller's replies arrive. Real time uses the newest
    # command whatever its seq. The controller answers seq 0..4 and 6..10, the reply to 5 only
    # after measurement 6 (late); the period after measurement 5 can get no command (the
    # reply to 5 is only sent once measurement 6 is out), so at least one period is missed;
    # each of the 10 periods either used a command or is missed.
    used, missed, late = s.get("used", -1), s.get("missed", -1), s.get("late", -1)
    ck(late >= 1, f"the reply to seq 5 is late: late {late}")
    ck(missed >= 1, f"the period after seq 5 is missed: missed {missed}")
    ck(used + missed >= 10 and used <= 11, f"every period used a command or is missed: "
       f"used {used} + missed {missed} >= 10, used <= 11 answers")
    ck(s.get("wrong_size", -1) <= 1 and s.get("received", -1) == used + s.get("wrong_size", -1),
       f"received = used + wrong size: {s.get('received')} = {used} + {s.get('wrong_size')}")
    first_miss = re.search(r"real time: no HF_CMD during the 0\.500 s after measurement seq (\d+)",
                           p.stderr)
    ck(first_miss is not None and int(first_miss.group(1)) <= 5,
       f"the first missed period is reported (seq {first_miss and first_miss.group(1)})")
    # the one NaN command (the answer to seq 8) is counted once, not once per 0.1 s sub-step
    # while it is held; if a loaded machine delayed it past the run's end, it counts 0
    bad = s.get("bad_set_points", -1)
    ck(bad == 1 if used >= 10 else bad in (0, 1),
       f"the NaN set point is counted once in real time: {bad}")
    ck(rep.get("sim_time_ok") == "1", "sim_time_us = seq * 0.5 s")
    ck(rep.get("feedback_failed_thr1") == "1", "LCM fault applied in real time")
    ck(len(rows) == 11, "11 CSV rows")


def case_lockstep(plant, ck, argv):
    rc = in_netns(argv)
    if rc is not None:
        sys.exit(rc)
    # A reply timeout of 3 s, far above any reply time: the controller never answers seq 5
    # before measurement 6 (which only comes after the timeout), so that is the one timeout.
    p, rep, header, rows = with_fake_controller(plant, ck, ["--lockstep", "--reply-timeout", "3"])
    ck(p.returncode == 0, "lockstep: exit 0")
    s = summary_numbers(p.stdout)
    ck(s.get("measurements") == 11, "11 measurements (5 s / 0.5 s + 1)")
    got = tuple(s.get(k) for k in ("received", "used", "missed", "late", "unmatched",
                                   "wrong_size"))
    ck(got == (11, 9, 1, 1, 0, 1),
       f"received 11, used 9, missed 1, late 1, unmatched 0, wrong size 1: got {got}")
    ck("timeout: no HF_CMD answered measurement seq 5" in p.stderr, "the timeout is reported")
    ck(s.get("bad_set_points") == 1, "the NaN set point for thruster 0 is refused and counted")
    ck((s.get("faults_applied"), s.get("faults_rejected")) == (2, 1),
       "LCM faults: 2 applied, 1 rejected")
    # position dropout sent with measurement 7, applied from measurement 8 on
    ck(rep.get("pos_valid_until") == "7", f"VALID_POS until seq 7: {rep.get('pos_valid_until')}")
    ck(rep.get("pos_nan_after_dropout") == "1", "dropped-out position is NaN")
    ck(rep.get("setpoint_before_first_meas") == "1", "mission (setpoint) before measurement 0")
    ck(rep.get("sim_time_ok") == "1", "sim_time_us = seq * 0.5 s on every measurement")
    # 1 Hz position fixes, 10 Hz heading (vessel file) under 2 Hz measurements
    ck(rep.get("pos_fresh") in ("5", "6"), f"position fresh on every 2nd measurement: {rep.get('pos_fresh')} of 11")
    ck(rep.get("heading_fresh") == "11", "heading fresh on every measurement")
    ck(rep.get("setpoint_heading_ok") == "1", "set point heading 180 deg = -pi wrapped")
    ck(rep.get("feedback_failed_thr1") == "1", "thruster_feedback_t shows FAULT_FAILED on index 1")
    col = {name: i for i, name in enumerate(header)}
    # the controller's 200 kN on No.6 (index 5) drives the plant: its shaft spins up at the
    # vessel file's 6 rpm/s limit (reaching 200 kN takes longer than this 5 s run)
    thr5 = [r[col["thr5_thrust_N"]] for r in rows]
    rpm5 = [r[col["thr5_rpm"]] for r in rows]
    ck(all(thr5[k + 1] > thr5[k] for k in range(len(thr5) - 1)) and thr5[-1] > 10e3,
       f"No.6 thrust rises under the controller's command ({thr5[-1]:.0f} N at 5 s)")
    ck(all(0.0 <= rpm5[k] <= 6.0 * 0.5 * k + 1e-6 for k in range(len(rpm5))),
       "No.6 shaft speed within the 6 rpm/s rate limit")
    f1 = [int(r[col["thr1_faults"]]) for r in rows]
    ck(f1[0] & 1 == 0 and f1[-1] & 1 == 1, "CSV: thruster 1 healthy at start, failed at the end")
    f0 = [int(r[col["thr0_faults"]]) for r in rows]
    # seq 5 went unanswered: FAULT_NO_COMMAND (32) on measurement 6's truth row, gone on 7
    ck(f0[6] & 32 and not f0[7] & 32, "FAULT_NO_COMMAND after the missed reply only")
    # the NaN command answered seq 8: FAULT_BAD_COMMAND (16) on thruster 0 in row 9, no thrust
    ck(not f0[8] & 16 and f0[9] & 16, "FAULT_BAD_COMMAND on thruster 0 after the NaN set point")
    ck(all(math.isfinite(v) for r in rows for v in r), "ground truth stays finite")


def case_timeout(plant, ck, argv):
    rc = in_netns(argv)
    if rc is not None:
        sys.exit(rc)
    sc = os.path.join(HERE, "data/lockstep_tanker.toml")
    p = run([plant, "--scenario", sc, "--lockstep", "--lcm-url", URL, "--reply-timeout", "0.05",
             "--duration", "60"])
    ck(p.returncode == 3, "no controller: exit 3")
    ck("lockstep: timeout: no HF_CMD answered measurement seq 0 (sim t 0.000 s) within 0.050 s"
       in p.stderr, "first timeout reported with seq, sim time and timeout")
    ck("10 consecutive timeouts: no controller is answering" in p.stderr, "abort reported")
    ck(summary_numbers(p.stdout).get("missed") == 10, "summary: missed 10")
    ck("STOPPED: no controller answered" in p.stdout, "summary says stopped")


def main(argv):
    if len(argv) != 3:
        print(__doc__)
        return 2
    plant, case = argv[1], argv[2]
    ck = Check()
    cases = {"cli": case_cli, "bad_scenario": case_bad_scenario, "open_loop": case_open_loop,
             "realtime": case_realtime, "wind_gust": case_wind_gust}
    if case in cases:
        cases[case](plant, ck)
    elif case == "lockstep":
        case_lockstep(plant, ck, argv)
    elif case == "realtime_closed_loop":
        case_realtime_closed_loop(plant, ck, argv)
    elif case == "timeout":
        case_timeout(plant, ck, argv)
    else:
        print(f"unknown case {case}")
        return 2
    print(f"{case}: {ck.fails} failures")
    return 1 if ck.fails else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
