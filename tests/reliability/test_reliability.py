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

  heading_frozen_still
                    [DP-tanker] Env-I, all thrusters, lockstep, 900 s simulated: the compass
                    freezes at 600 s (the scenario's sensor_freeze: last value repeated bit for
                    bit, still valid) with the vessel at rest on its set point, no turn. The
                    controller's still rule reports it (ALARM_HEADING_FROZEN in HF_STATUS,
                    n_meas_rejected[REJ_HEADING_FROZEN] counting) 9 to 12.5 s after the freeze
                    (10 s after the frozen value was first reported, one sample before the
                    freeze) and keeps it to the end; the BLS stays inside the 50 m watch circle
                    for 240 s after the freeze; every HF_CMD is finite and within the vessel
                    file's ratings and the plant flags no bad command. The same run without
                    the freeze (the control) raises no heading-frozen alarm, rejects no heading
                    as frozen and keeps the BLS inside the circle to the end. Prints the
                    detection time, the BLS figures and when (if) the BLS left the circle in
                    the last 60 s (docs/safety.md: the heading estimate drifts without compass).

usage: test_reliability.py HF_CONTROLLER HF_PLANT CASE
(PYTHONPATH must hold the generated holdfast types.) A binary without the option a case needs
(--drop-meas, --state-file) fails the case. Network: inside `unshare -n` (loopback with a multicast route), ttl=0.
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


def lockstep(ctl, plant, out_dir, duration, plant_args, scenario=ENV1):
    os.makedirs(out_dir, exist_ok=True)
    csv_path = os.path.join(out_dir, "truth.csv")
    c = subprocess.Popen([ctl, "--vessel", TANKER, "--lcm-url", URL, "--lockstep"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    early = wait_line(c, "hf-controller: vessel ")
    p = subprocess.run([plant, "--scenario", scenario, "--lcm-url", URL, "--lockstep", "--quiet",
                        "--duration", str(duration), "--csv", csv_path] + plant_args,
                       capture_output=True, text=True, timeout=1500)
    c.terminate()
    co, ce = c.communicate(timeout=60)
    return p, (co, early + ce, c.returncode), csv_path


def case_meas_drop_10pct(ctl, plant, argv):
    if not plant_has(plant, "--drop-meas"):
        print("FAIL hf-plant has no --drop-meas")
        return 1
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
        print("FAIL hf-controller has no --state-file")
        return 1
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


def tanker_ratings():
    import tomllib
    with open(TANKER, "rb") as f:
        v = tomllib.load(f)
    out = []
    for t in v["thruster"]:
        lo = math.radians(t.get("angle_min_deg", -180.0))
        hi = math.radians(t.get("angle_max_deg", 180.0))
        out.append((t["max_thrust_fwd_N"], t["max_thrust_rev_N"], lo, hi))
    return out


def case_heading_frozen_still(ctl, plant, argv):
    if (rc := in_netns(argv)) is not None:
        return rc
    import tempfile
    import threading
    import lcm
    import holdfast
    CS = holdfast.controller_status_t
    t_freeze, duration, hold_s = 600.0, 900.0, 240.0
    tmp = tempfile.mkdtemp(prefix="hf_freeze_")
    with open(ENV1) as f:
        text = f.read()
    text = text.replace('vessel = "../vessels/shuttle_tanker.toml"', f'vessel = "{TANKER}"')
    assert TANKER in text
    freeze_toml = os.path.join(tmp, "tanker_env1_heading_freeze.toml")
    with open(freeze_toml, "w") as f:
        f.write(text + f'\n[[failure]]\nat_s = {t_freeze}\naction = "sensor_freeze"\n'
                'sensor = "heading"\n')
    rating = tanker_ratings()
    lc = lcm.LCM(URL)
    rec = {"status": [], "cmd": []}

    def on_status(_c, d):
        m = CS.decode(d)
        rec["status"].append((m.meas_sim_time_us * 1e-6, m.alarms,
                              m.n_meas_rejected[CS.REJ_HEADING_FROZEN], m.est_pose[2],
                              m.est_pose[0], m.est_pose[1]))

    def on_cmd(_c, d):
        m = holdfast.thruster_command_t.decode(d)
        rec["cmd"].append((m.meas_sim_time_us * 1e-6, m.n_thrusters, list(m.thrust_N),
                           list(m.rpm), list(m.angle_rad)))

    lc.subscribe("HF_STATUS", on_status)
    lc.subscribe("HF_CMD", on_cmd)
    stop = threading.Event()

    def pump():
        while not stop.is_set():
            lc.handle_timeout(50)

    th = threading.Thread(target=pump, daemon=True)
    th.start()
    fails = 0

    def check(ok, what):
        nonlocal fails
        print(("ok   " if ok else "FAIL ") + what)
        fails += not ok

    def bad_cmds(cmds):
        bad = 0
        for _t, n, thrust, rpm, ang in cmds:
            ok = n == len(rating)
            for i, (fwd, rev, lo, hi) in enumerate(rating[:n]):
                ok = ok and math.isfinite(thrust[i]) and -rev <= thrust[i] <= fwd
                ok = ok and (math.isnan(rpm[i]) or math.isfinite(rpm[i]))
                ok = ok and math.isfinite(ang[i]) and lo - 1e-9 <= ang[i] <= hi + 1e-9
            bad += not ok
        return bad

    def plant_bad_cmd_rows(csv_path):
        n = 0
        with open(csv_path) as f:
            for row in csv.DictReader(f):
                n += any(int(float(row[f"thr{i}_faults"])) & 16 for i in range(len(rating)))
        return n

    out = os.path.join(os.getcwd(), "reliability_out")
    res = {}
    for label, scen in (("freeze", freeze_toml), ("control", ENV1)):
        rec["status"], rec["cmd"] = [], []
        t0 = time.monotonic()
        p, (co, ce, crc), csv_path = lockstep(ctl, plant, os.path.join(out, "hdg_" + label),
                                              duration, [], scenario=scen)
        time.sleep(1.0)  # the last datagrams
        wall = time.monotonic() - t0
        status, cmds = sorted(rec["status"]), list(rec["cmd"])
        print(f"--- {label}: plant exit {p.returncode}, controller exit {crc}, {wall:.0f} s wall, "
              f"{len(status)} HF_STATUS and {len(cmds)} HF_CMD received")
        for line in (p.stdout + p.stderr).splitlines()[:30]:
            print("  | " + line)
        for line in co.splitlines()[:20]:
            print("  c " + line)
        check(p.returncode == 0 and len(status) >= 0.95 * duration / 0.5,
              f"{label}: run complete, at least 95 % of the statuses received")
        if os.environ.get("HF_TRACE"):
            truth = {}
            with open(csv_path) as f:
                for row in csv.DictReader(f):
                    truth[round(float(row["t_s"]), 1)] = row
            for s_ in status[::40]:
                r_ = truth.get(round(s_[0], 1))
                if r_ and s_[0] > 560:
                    print(f"  trace t {s_[0]:.0f} psi true {math.degrees(float(r_['psi_rad'])):.3f} est "
                          f"{math.degrees(s_[3]):.3f}; x true {float(r_['x_m']):.2f} est {s_[4]:.2f}; "
                          f"y true {float(r_['y_m']):.2f} est {s_[5]:.2f}")
        cp = []
        with open(csv_path) as f:
            for row in csv.DictReader(f):
                cp.append((float(row["t_s"]), float(row["cp_err_m"])))
        t_end = t_freeze + hold_s if label == "freeze" else duration
        win = [d for t, d in cp if t_freeze <= t <= t_end + 1e-9]
        after_all = [d for t, d in cp if t >= t_freeze]
        out_t = next((t for t, d in cp if t >= t_freeze and d >= WATCH_CIRCLE_M), None)
        st_after = {"max": max(win), "mean": sum(win) / len(win),
                    "max_all": max(after_all), "out_t": out_t} if win else None
        res[label] = (status, st_after)
        nb = bad_cmds(cmds)
        check(bool(cmds) and nb == 0, f"{label}: every HF_CMD finite and within rating "
              f"({len(cmds)} commands, {nb} bad)")
        nr = plant_bad_cmd_rows(csv_path)
        check(nr == 0, f"{label}: the plant flagged no bad command ({nr} rows)")
        check(st_after is not None and st_after["max"] < WATCH_CIRCLE_M,
              f"{label}: BLS inside the {WATCH_CIRCLE_M:.0f} m circle from {t_freeze:.0f} to "
              f"{t_end:.0f} s: max {st_after['max'] if st_after else float('nan'):.2f} m, mean "
              f"{st_after['mean'] if st_after else float('nan'):.2f} m")
        if label == "control":
            na = sum(1 for _t, a, _n, *_ in status if a & CS.ALARM_HEADING_FROZEN)
            nrej = max((n for _t, _a, n, *_ in status), default=0)
            check(na == 0 and nrej == 0, f"control: no heading-frozen alarm ({na} statuses) and "
                  f"no heading rejected as frozen ({nrej})")
            continue
        before = [s_ for s_ in status if s_[0] < t_freeze]
        check(bool(before) and not any(a & CS.ALARM_HEADING_FROZEN for _t, a, _n, *_ in before),
              "freeze: no heading-frozen alarm before the freeze")
        first = next((s_ for s_ in status if s_[1] & CS.ALARM_HEADING_FROZEN), None)
        first_rej = next((s_ for s_ in status if s_[2] > 0), None)
        if first is None or first_rej is None:
            check(False, "freeze: ALARM_HEADING_FROZEN raised")
            continue
        t_det = first[0] - t_freeze
        # independent of lost datagrams: the counter counts one rejection per measurement
        t_det_count = first_rej[0] - (first_rej[2] - 1) * 0.5 - t_freeze
        print(f"figure: heading frozen at {t_freeze:.0f} s (vessel at rest): ALARM_HEADING_FROZEN "
              f"{t_det:.1f} s after the freeze (from the REJ_HEADING_FROZEN counter "
              f"{t_det_count:.1f} s)")
        check(9.0 <= t_det <= 12.5 and abs(t_det - t_det_count) <= 0.51,
              f"freeze: detected {t_det:.1f} s after the freeze (9 .. 12.5 s)")
        after = [s_ for s_ in status if s_[0] >= first[0]]
        held = all(a & CS.ALARM_HEADING_FROZEN for _t, a, _n, *_ in after)
        check(held and after[-1][2] >= 0.95 * (duration - first[0]) / 0.5,
              f"freeze: alarm held to the end ({len(after)} statuses), "
              f"{after[-1][2]} headings rejected as frozen")
    stop.set()
    th.join()
    if res.get("freeze") and res.get("control") and res["freeze"][1] and res["control"][1]:
        f2, c2 = res["freeze"][1], res["control"][1]
        left = (f"left the circle at {f2['out_t']:.1f} s ({f2['out_t'] - t_freeze:.1f} s after "
                f"the freeze)" if f2["out_t"] is not None else "never left the circle")
        print(f"figures: BLS, frozen compass: {t_freeze:.0f}..{t_freeze + hold_s:.0f} s max "
              f"{f2['max']:.2f} m, mean {f2['mean']:.2f} m; to {duration:.0f} s max "
              f"{f2['max_all']:.2f} m, {left}; control {t_freeze:.0f}..{duration:.0f} s max "
              f"{c2['max']:.2f} m, mean {c2['mean']:.2f} m")
    import shutil
    shutil.rmtree(tmp, ignore_errors=True)
    print(f"heading_frozen_still: {'FAILED' if fails else 'passed'} ({fails} failures)")
    return 1 if fails else 0


CASES = {n[5:]: f for n, f in globals().items() if n.startswith("case_")}


def main():
    if len(sys.argv) != 4 or sys.argv[3] not in CASES:
        print(__doc__)
        return 2
    return CASES[sys.argv[3]](sys.argv[1], sys.argv[2], sys.argv)


if __name__ == "__main__":
    sys.exit(main())
