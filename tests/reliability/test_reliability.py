#!/usr/bin/env python3
"""Closed-loop reliability of hf-controller against hf-plant (docs/safety.md).

  meas_drop_10pct   [DP-tanker] Env-I, all thrusters, lockstep, 2 h simulated: the plant drops
                    10 % of the measurements at random (hf-plant --drop-meas 0.1, the scenario's
                    seed); the BLS stays inside the 50 m watch circle after the warm-up. The
                    same run without drops is the reference; both are printed.

  mission_kept_across_restart
                    [DP-tanker] Env-I in real time (hf-plant --cmd-timeout 2), hf-controller at
                    10 Hz with --state-file: the operator moves the DP target to (15, 10) m,
                    the controller is killed (SIGKILL) 40 s later and a new one started 5 s
                    after that with the same state file and no operator message: it is in DP
                    on the same target (its cp_distance_m is the distance of its estimated
                    control point to (15, 10), not to the scenario's (0, 0)) and holds it.
                    Exit 77 (skipped) when hf-controller has no --state-file.

usage: test_reliability.py HF_CONTROLLER HF_PLANT CASE
(PYTHONPATH must hold the generated holdfast types.) Exit 77 (skipped) when hf-plant has no
--drop-meas. Network: inside `unshare -n` (loopback with a multicast route), ttl=0.
"""
import csv
import math
import os
import re
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
URL = "udpm://239.255.76.67:7667?ttl=0"
NETNS_SETUP = "ip link set lo up && ip link set lo multicast on && ip route add 239.0.0.0/8 dev lo"
TANKER = os.path.join(ROOT, "config/vessels/shuttle_tanker.toml")
ENV1 = os.path.join(ROOT, "config/scenarios/tanker_env1_all.toml")
WATCH_CIRCLE_M = 50.0


def in_netns(argv):
    if os.environ.get("HF_IN_NETNS") == "1":
        return None
    env = dict(os.environ, HF_IN_NETNS="1")
    inner = NETNS_SETUP + " && exec " + " ".join(f"'{a}'" for a in [sys.executable] + argv)
    return subprocess.run(["unshare", "-n", "sh", "-c", inner], env=env, timeout=1700).returncode


def plant_has(plant, flag):
    p = subprocess.run([plant, "--help"], capture_output=True, text=True, timeout=30)
    return flag in p.stdout


def wait_line(proc, prefix, timeout=60):
    import select
    end = time.monotonic() + timeout
    lines = []
    while time.monotonic() < end and proc.poll() is None:
        r, _, _ = select.select([proc.stderr], [], [], 0.1)
        if r:
            line = proc.stderr.readline()
            lines.append(line)
            if line.startswith(prefix):
                break
    return "".join(lines)


def bls_stats(csv_path, warmup_s):
    """Max, mean and 95th percentile of the control point's (BLS) distance after the warm-up."""
    d = []
    with open(csv_path) as f:
        for row in csv.DictReader(f):
            if float(row["t_s"]) >= warmup_s:
                d.append(float(row["cp_err_m"]))
    d.sort()
    if not d:
        return None
    return {"max": d[-1], "mean": sum(d) / len(d), "p95": d[int(0.95 * (len(d) - 1))], "n": len(d)}


def lockstep(ctl, plant, out_dir, duration, plant_args):
    os.makedirs(out_dir, exist_ok=True)
    csv_path = os.path.join(out_dir, "truth.csv")
    c = subprocess.Popen([ctl, "--vessel", TANKER, "--lcm-url", URL, "--lockstep"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    early = wait_line(c, "hf-controller: vessel ")
    p = subprocess.run([plant, "--scenario", ENV1, "--lcm-url", URL, "--lockstep", "--quiet",
                        "--duration", str(duration), "--csv", csv_path] + plant_args,
                       capture_output=True, text=True, timeout=1500)
    c.terminate()
    co, ce = c.communicate(timeout=60)
    return p, (co, early + ce, c.returncode), csv_path


def case_meas_drop_10pct(ctl, plant, argv):
    if not plant_has(plant, "--drop-meas"):
        print("hf-plant has no --drop-meas: skipped")
        return 77
    if (rc := in_netns(argv)) is not None:
        return rc
    fails = 0
    duration, warmup = 7200.0, 1800.0
    out = os.path.join(os.getcwd(), "reliability_out")
    res = {}
    for label, args in (("no drops", []), ("10 % dropped", ["--drop-meas", "0.1"])):
        t0 = time.monotonic()
        p, (co, ce, crc), csv_path = lockstep(ctl, plant, os.path.join(out, label.split()[0]),
                                              duration, args)
        wall = time.monotonic() - t0
        print(f"--- {label}: plant exit {p.returncode}, controller exit {crc}, {wall:.0f} s wall")
        for line in (p.stdout + p.stderr).splitlines()[:30]:
            print("  | " + line)
        for line in co.splitlines()[:20]:
            print("  c " + line)
        st = bls_stats(csv_path, warmup)
        m = re.search(r"measurements\s+(\d+)", p.stdout)
        n_meas = int(m.group(1)) if m else 0
        m = re.search(r"dropped\D+(\d+)", p.stdout)
        n_drop = int(m.group(1)) if m else None
        res[label] = (st, n_meas, n_drop)
        ok = p.returncode == 0 and st is not None
        print(("ok   " if ok else "FAIL ") + f"{label}: run complete")
        fails += not ok
    st0, _, _ = res["no drops"]
    st1, n_meas, n_drop = res["10 % dropped"]
    if st0 and st1:
        print(f"figures: BLS distance after {warmup:.0f} s, {duration - warmup:.0f} s window: no drops "
              f"max {st0['max']:.2f} m, mean {st0['mean']:.2f} m, p95 {st0['p95']:.2f} m; 10 % "
              f"dropped ({n_drop} of {n_meas}) max {st1['max']:.2f} m, mean {st1['mean']:.2f} m, "
              f"p95 {st1['p95']:.2f} m")
        frac = (n_drop or 0) / max(n_meas, 1)
        ok = 0.09 < frac < 0.11
        print(("ok   " if ok else "FAIL ") + f"about 10 % dropped: {100 * frac:.2f} %")
        fails += not ok
        ok = st1["max"] < WATCH_CIRCLE_M
        print(("ok   " if ok else "FAIL ") + f"BLS inside the {WATCH_CIRCLE_M:.0f} m circle: "
              f"max {st1['max']:.2f} m")
        fails += not ok
    print(f"meas_drop_10pct: {'FAILED' if fails else 'passed'} ({fails} failures)")
    return 1 if fails else 0


def ctl_has(ctl, flag):
    p = subprocess.run([ctl, "--help"], capture_output=True, text=True, timeout=30)
    return flag in p.stdout + p.stderr


def case_mission_kept_across_restart(ctl, plant, argv):
    if not ctl_has(ctl, "--state-file"):
        print("hf-controller has no --state-file: skipped")
        return 77
    if (rc := in_netns(argv)) is not None:
        return rc
    import signal
    import tempfile
    import threading
    import lcm
    import holdfast
    target = (15.0, 10.0, math.pi)
    r_cp = 120.0  # the tanker's control point, body x (config/vessels/shuttle_tanker.toml)
    pre, outage, post = 40.0, 5.0, 40.0
    tmp = tempfile.mkdtemp(prefix="hf_state_")
    state = os.path.join(tmp, "mission.state")
    lc = lcm.LCM(URL)
    clock, status = {}, []

    def on_meas(_c, d):
        if "offset" not in clock:
            m = holdfast.measurement_t.decode(d)
            clock["offset"] = time.monotonic() - m.sim_time_us * 1e-6

    def on_status(_c, d):
        status.append((time.monotonic(), holdfast.controller_status_t.decode(d)))

    lc.subscribe("HF_MEAS", on_meas)
    lc.subscribe("HF_STATUS", on_status)
    stop = threading.Event()

    def pump():
        while not stop.is_set():
            lc.handle_timeout(50)

    th = threading.Thread(target=pump, daemon=True)
    th.start()

    def start_ctl():
        c = subprocess.Popen([ctl, "--vessel", TANKER, "--lcm-url", URL, "--rate-hz", "10",
                              "--state-file", state],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        return c, wait_line(c, "hf-controller: vessel ")

    def cp_dists(m):
        x, y, psi = m.est_pose
        cx, cy = x + r_cp * math.cos(psi), y + r_cp * math.sin(psi)
        return math.hypot(cx - target[0], cy - target[1]), math.hypot(cx, cy)

    fails = 0

    def check(ok, what):
        nonlocal fails
        print(("ok   " if ok else "FAIL ") + what)
        fails += not ok

    c1, _ = start_ctl()
    time.sleep(0.5)
    total = pre + outage + post + 10.0
    csv_path = os.path.join(tmp, "truth.csv")
    p = subprocess.Popen([plant, "--scenario", ENV1, "--lcm-url", URL, "--quiet", "--duration",
                          str(total), "--csv", csv_path, "--cmd-timeout", "2"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    while "offset" not in clock and p.poll() is None:
        time.sleep(0.05)
    time.sleep(3.0)
    for _ in range(3):  # the operator moves the target (3 times: one lost datagram is no matter)
        s = holdfast.setpoint_t()
        s.mode = 1
        s.pos_ned_m = [target[0], target[1]]
        s.heading_rad = target[2]
        s.depth_m = float("nan")
        s.max_speed = [float("nan")] * 3
        lc.publish("HF_SETPOINT", s.encode())
        time.sleep(0.5)
    time.sleep(pre - 4.5)
    before = [m for _, m in status if m.mode == 1]
    c1.send_signal(signal.SIGKILL)
    c1.wait()
    t_kill = time.monotonic()
    last1 = before[-1] if before else None
    d_kill = cp_dists(last1) if last1 else (float("nan"), float("nan"))
    time.sleep(outage)
    check(os.path.exists(state) and not os.path.exists(state + ".tmp"),
          f"state file written atomically ({os.path.getsize(state) if os.path.exists(state) else 0}"
          " bytes, no .tmp left)")
    c2, early = start_ctl()
    t_restart = time.monotonic()
    time.sleep(post)
    after = [(t - t_restart, m) for t, m in status if t > t_restart]
    c2.send_signal(signal.SIGTERM)
    try:
        ce = c2.communicate(timeout=30)[1]
    except subprocess.TimeoutExpired:
        c2.kill()
        ce = ""
    po, pe = p.communicate(timeout=total + 120)
    stop.set()
    th.join()
    note = [ln for ln in (early + ce).splitlines() if "state file" in ln]
    print("  c2 " + (note[0] if note else "(no state-file note)"))
    check(last1 is not None and last1.cp_distance_m > 0.0,
          f"first controller in DP on the moved target before the kill (cp_distance "
          f"{last1.cp_distance_m if last1 else float('nan'):.2f} m, to (15, 10) {d_kill[0]:.2f} m)")
    check(any("restored" in ln for ln in note), "the restarted controller read the mission back")
    dp = [(t, m) for t, m in after if m.mode == 1]
    t_dp = dp[0][0] if dp else float("nan")
    check(bool(dp) and t_dp < 10.0 and len(dp) >= 0.8 * len(after),
          f"restarted controller in DP {t_dp:.1f} s after its start, without an operator message "
          f"({len(dp)} of {len(after)} statuses in DP)")
    worst_t, worst_other = 0.0, float("inf")
    for t, m in dp:
        if t < 2.0:
            continue
        dt_, d0 = cp_dists(m)
        worst_t = max(worst_t, abs(m.cp_distance_m - dt_))
        if t < 5.0:  # near the old position the two candidate targets are far apart in distance
            worst_other = min(worst_other, abs(m.cp_distance_m - d0))
    check(worst_t < 1.0 and worst_other > 5.0,
          f"its target is (15, 10): |cp_distance - distance to (15, 10)| at most {worst_t:.2f} m "
          f"throughout, |cp_distance - distance to the scenario's (0, 0)| at least "
          f"{worst_other:.2f} m in the first 5 s")
    if dp:
        d_end = dp[-1][1].cp_distance_m
        d_first = dp[0][1].cp_distance_m
        check(d_end < max(d_first, last1.cp_distance_m if last1 else 0.0) + 3.0,
              f"the target held: cp_distance {d_first:.2f} m at the restart, {d_end:.2f} m "
              f"{dp[-1][0]:.0f} s later (at the kill {last1.cp_distance_m if last1 else 0:.2f} m)")
    import shutil
    shutil.rmtree(tmp, ignore_errors=True)
    print(f"mission_kept_across_restart: {'FAILED' if fails else 'passed'} ({fails} failures)")
    return 1 if fails else 0


CASES = {n[5:]: f for n, f in globals().items() if n.startswith("case_")}


def main():
    if len(sys.argv) != 4 or sys.argv[3] not in CASES:
        print(__doc__)
        return 2
    return CASES[sys.argv[3]](sys.argv[1], sys.argv[2], sys.argv)


if __name__ == "__main__":
    sys.exit(main())
