#!/usr/bin/env python3
"""End-to-end tests of the hf-controller executable (one CTest test per case):

  cli                   unknown flags and bad values are refused (exit 2), --help works
  bad_vessel            a bad vessel file is refused with file:line: field (exit 1)
  lockstep_closed_loop  600 s of [DP-tanker] Env-I against hf-plant --lockstep: every
                        measurement answered on time (hf-plant's counters), every command
                        finite and within the vessel file's ratings, the BLS kept in the circle
  rov_track_lockstep    [ROV-Walsh] track over LCM (rov_track_all, 10 Hz): waypoints and TRACK
                        taken from the plant's mission, Walsh allocation, depth loop on the
                        vertical thrusters; every command answered, finite and within ratings
  sigterm_stops_thrust  SIGTERM while thrusting: one last all-zero command, exit 0, summary
  refused_set_point     a set point 10 km away is refused and counted; DP stays on the old one
  thruster_fault        No.6 fails, then power group 1 is lost (scenario schedule): the command
                        answering the first feedback that reports FAULT_FAILED / FAULT_POWER_LOST
                        has zero thrust for those thrusters (the same tick), and every later one
  realtime              --rate-hz against hf-plant in real time: runs, publishes jitter and
                        overrun counters, summary has the percentiles (no timing assertion)
  sigint_realtime       SIGINT in the real-time loop: one last all-zero command, exit 0, summary
  realtime_not_permitted  without CAP_SYS_NICE / CAP_IPC_LOCK (setpriv) and a 64 kB memlock
                        limit: exactly one stderr line says SCHED_FIFO and mlockall were refused
                        and why, and the loop runs anyway
  heap_steady_state     hf-controller-heapcount in lockstep: zero heap calls (malloc, calloc,
                        realloc, free, memalign family; the whole process, LCM included) over
                        10^4 steady-state ticks, and a non-zero count at start-up (the counter
                        sees LCM's allocations)
  heap_steady_state_realtime  the same in the real-time loop (--rate-hz 1000, ROV track against
                        the real-time plant: 10 Hz measurements, feedback and truth traffic)

usage: test_controller_e2e.py HF_CONTROLLER HF_PLANT HEAPCOUNT_EXE_OR_EMPTY CASE
(PYTHONPATH must hold the generated holdfast types.) Network: every LCM case runs inside
`unshare -n` (a private network namespace with only loopback and a multicast route); the URL
has ttl=0 as well, so no packet leaves the machine.
"""
import math
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
URL = "udpm://239.255.76.67:7667?ttl=0"
NETNS_SETUP = "ip link set lo up && ip link set lo multicast on && ip route add 239.0.0.0/8 dev lo"
TANKER = os.path.join(ROOT, "config/vessels/shuttle_tanker.toml")
ENV1 = os.path.join(ROOT, "config/scenarios/tanker_env1_all.toml")


class Check:
    def __init__(self):
        self.fails = 0

    def __call__(self, cond, what):
        print(("ok   " if cond else "FAIL ") + what, flush=True)
        if not cond:
            self.fails += 1
        return cond


def show(name, p_out, p_err, rc):
    print(f"--- {name}: exit {rc}")
    for line in (p_out + p_err).splitlines()[:40]:
        print("  | " + line)


def run(args, timeout=60):
    p = subprocess.run(args, capture_output=True, text=True, timeout=timeout)
    show(" ".join(os.path.basename(a) for a in args[:1]) + " " + " ".join(args[1:]), p.stdout,
         p.stderr, p.returncode)
    return p


def in_netns(argv):
    """Re-run this script's case inside a private network namespace."""
    if os.environ.get("HF_IN_NETNS") == "1":
        return None
    env = dict(os.environ, HF_IN_NETNS="1")
    inner = NETNS_SETUP + " && exec " + " ".join(f"'{a}'" for a in [sys.executable] + argv)
    p = subprocess.run(["unshare", "-n", "sh", "-c", inner], env=env, timeout=280)
    return p.returncode


def ratings(vessel_path):
    with open(vessel_path, "rb") as f:
        v = tomllib.load(f)
    out = []
    for t in v["thruster"]:
        lo = math.radians(t.get("angle_min_deg", 0.0))
        hi = math.radians(t.get("angle_max_deg", 0.0))
        out.append((t["type"], t["max_thrust_fwd_N"], t["max_thrust_rev_N"], lo, hi))
    return out


def cmd_within_ratings(c, rat):
    if c.n_thrusters != len(rat):
        return False
    for i, (typ, fwd, rev, lo, hi) in enumerate(rat):
        vals = (c.thrust_N[i], c.rpm[i], c.angle_rad[i])
        if not all(math.isfinite(x) for x in vals):
            return False
        if not (-rev * (1 + 1e-9) - 1e-9 <= c.thrust_N[i] <= fwd * (1 + 1e-9)):
            return False
        if typ in ("azimuth", "main_rudder") and not (lo - 1e-9 <= c.angle_rad[i] <= hi + 1e-9):
            return False
    return True


def plant_numbers(text):
    """hf-plant's summary counters."""
    out = {}
    m = re.search(r"measurements\s+(\d+)", text)
    if m:
        out["measurements"] = int(m.group(1))
    m = re.search(r"received (\d+), used (\d+), missed (\d+) \([^)]*\), late (\d+), unmatched (\d+), "
                  r"wrong size (\d+)", text)
    if m:
        for k, v in zip(("received", "used", "missed", "late", "unmatched", "wrong_size"),
                        m.groups()):
            out[k] = int(v)
    m = re.search(r"control point err .*?max ([\d.]+) m, mean ([\d.]+) m", text)
    if m:
        out["cp_max"], out["cp_mean"] = float(m.group(1)), float(m.group(2))
    m = re.search(r"bad set points\s+(\d+)", text)
    if m:
        out["bad_set_points"] = int(m.group(1))
    return out


class Bus:
    """LCM listener of the test (inside the namespace): records HF_CMD, HF_STATUS, HF_THR_FB."""

    def __init__(self):
        import lcm
        import holdfast
        self.h = holdfast
        self.lc = lcm.LCM(URL)
        self.cmds, self.status, self.fb = [], [], []
        for ch, lst, typ in (("HF_CMD", self.cmds, holdfast.thruster_command_t),
                             ("HF_STATUS", self.status, holdfast.controller_status_t),
                             ("HF_THR_FB", self.fb, holdfast.thruster_feedback_t)):
            s = self.lc.subscribe(ch, lambda _c, data, lst=lst, typ=typ: lst.append(typ.decode(data)))
            s.set_queue_capacity(1000000)

    def pump(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.lc.handle_timeout(20)

    def publish(self, channel, msg):
        self.lc.publish(channel, msg.encode())


def wait_subscribed(proc, timeout=60):
    """Wait for hf-controller's start-up note, printed once its LCM subscriptions exist (so a
    lockstep plant started now cannot publish measurement 0 into the void). Returns the lines
    read, to be added to the stderr collected later."""
    import select
    lines, end = [], time.monotonic() + timeout
    while time.monotonic() < end and proc.poll() is None:
        r, _, _ = select.select([proc.stderr], [], [], 0.1)
        if r:
            line = proc.stderr.readline()
            lines.append(line)
            if line.startswith("hf-controller: vessel "):
                break
    return "".join(lines)


def start_controller(exe, args, vessel=TANKER):
    c = subprocess.Popen([exe, "--vessel", vessel, "--lcm-url", URL] + args,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    c.early_err = wait_subscribed(c)
    return c


def start_plant(plant, args, scenario=ENV1):
    return subprocess.Popen([plant, "--scenario", scenario, "--lcm-url", URL, "--quiet"] + args,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def pump_until_exit(bus, procs, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end and any(p.poll() is None for p in procs):
        bus.pump(0.05)
    bus.pump(0.3)
    outs = []
    for p in procs:
        if p.poll() is None:
            p.kill()
        o, e = p.communicate()
        outs.append((o, getattr(p, "early_err", "") + e, p.returncode))
    return outs


def stop_cmd_ok(c):
    return (c.seq == -1 and c.enabled_mask == 0 and all(x == 0.0 for x in c.thrust_N)
            and all(x == 0.0 for x in c.rpm) and all(math.isfinite(x) for x in c.angle_rad))


# ---- cases --------------------------------------------------------------------------------------
def case_cli(ctl, plant, heap, ck, argv):
    bad = [
        (["--vessel", TANKER, "--bogus"], "unknown option '--bogus'"),
        (["--lockstep"], "--vessel FILE is required"),
        (["--vessel", TANKER, "--rate-hz", "0"], "'--rate-hz' must be a number in (0, 10000]"),
        (["--vessel", TANKER, "--rate-hz", "nan"], "'--rate-hz' must be a number"),
        (["--vessel", TANKER, "--rate-hz", "20001"], "'--rate-hz' must be a number"),
        (["--vessel", TANKER, "--duration", "-1"], "'--duration' must be a number > 0"),
        (["--vessel", TANKER, "--duration", "5s"], "'--duration' must be a number > 0"),
        (["--vessel", TANKER, "--status-every", "1.5"], "'--status-every' must be an integer"),
        (["--vessel", TANKER, "--lockstep", "--rate-hz", "5"], "exclude each other"),
        (["--vessel", TANKER, "--vessel", TANKER], "given twice"),
        (["--vessel", TANKER, "--lcm-url"], "'--lcm-url' needs a value"),
        (["--vessel", TANKER, "extra"], "unexpected argument 'extra'"),
    ]
    for args, msg in bad:
        p = run([ctl] + args)
        ck(p.returncode == 2 and msg in p.stderr, f"{' '.join(args[-2:])}: exit 2, '{msg}'")
    p = run([ctl, "--help"])
    ck(p.returncode == 0 and "--lockstep" in p.stdout and "--rate-hz" in p.stdout, "--help")


def case_bad_vessel(ctl, plant, heap, ck, argv):
    with tempfile.TemporaryDirectory() as d:
        bad = os.path.join(d, "bad.toml")
        with open(TANKER) as f:
            text = f.read()
        text = text.replace("max_thrust_fwd_N = 250e3", "max_thrust_fwd_N = -250e3", 1)
        line = text.splitlines().index("max_thrust_fwd_N = -250e3") + 1
        with open(bad, "w") as f:
            f.write(text)
        p = run([ctl, "--vessel", bad, "--lockstep", "--lcm-url", "memq://"])
        ck(p.returncode == 1, "bad vessel: exit 1")
        ck(f"{bad}:{line}:" in p.stderr and "thruster[4].max_thrust_fwd_N" in p.stderr,
           f"message names {bad}:{line}: thruster[4].max_thrust_fwd_N")
        p = run([ctl, "--vessel", os.path.join(d, "missing.toml"), "--lcm-url", "memq://"])
        ck(p.returncode == 1 and "missing.toml" in p.stderr, "missing file: exit 1, named")


def lockstep_run(ctl, plant, ck, duration, ctl_args=(), actions=None, plant_args=()):
    """Controller + plant in lockstep with the test listening; actions(bus) runs while pumping."""
    bus = Bus()
    c = start_controller(ctl, ["--lockstep"] + list(ctl_args))  # returns once subscribed
    bus.pump(0.1)
    p = start_plant(plant, ["--lockstep", "--duration", str(duration)] + list(plant_args))
    if actions:
        actions(bus, c, p)
    (co, ce, crc), (po, pe, prc) = pump_until_exit(bus, [c, p], 200)
    show("hf-controller", co, ce, crc)
    show("hf-plant", po, pe, prc)
    return bus, (co, ce, crc), (po, pe, prc)


def case_lockstep_closed_loop(ctl, plant, heap, ck, argv):
    if (rc := in_netns(argv)) is not None:
        sys.exit(rc)
    bus, (co, ce, crc), (po, pe, prc) = lockstep_run(ctl, plant, ck, 600,
                                                     ["--duration", "600"])
    s = plant_numbers(po)
    ck(prc == 0 and crc == 0, f"both exit 0 (plant {prc}, controller {crc})")
    ck(s.get("measurements") == 1201, f"1201 measurements: {s.get('measurements')}")
    got = tuple(s.get(k) for k in ("received", "used", "missed", "late", "unmatched", "wrong_size"))
    ck(got == (1200, 1200, 0, 0, 0, 0),
       f"plant: commands received 1200, used 1200, missed 0, late 0, unmatched 0, wrong size 0: {got}")
    ck(s.get("bad_set_points") == 0, "plant: no bad set point")
    rat = ratings(TANKER)
    tied = [c for c in bus.cmds if c.seq >= 0]
    ck(sorted(c.seq for c in tied) == list(range(1201)),
       f"one command per measurement seq 0..1200 ({len(tied)} seen)")
    ck(all(c.meas_sim_time_us == c.seq * 500000 for c in tied), "meas_sim_time_us = seq * 0.5 s")
    ck(all(cmd_within_ratings(c, rat) for c in bus.cmds),
       f"all {len(bus.cmds)} commands finite and within the vessel file's ratings")
    moving = sum(1 for c in tied if any(abs(x) > 1e3 for x in c.thrust_N))
    ck(moving > 1000, f"the controller thrusts ({moving} commands with > 1 kN somewhere)")
    ck(len(bus.cmds) >= 1 and stop_cmd_ok(bus.cmds[-1]), "last command: all stop (duration reached)")
    # [DP-tanker] Env-I: the BLS stays well inside the 50 m watch circle
    ck(s.get("cp_max", 1e9) < 25.0, f"control point error max {s.get('cp_max')} m < 25 m")
    st = [m for m in bus.status if m.seq >= 0]
    ck(len(st) == 1201 and all(m.n_refused == 0 and m.n_dropped == 0 for m in st),
       f"{len(st)} HF_STATUS, none refused or dropped")
    # the mission starts at the first fresh position fix (1 Hz fixes: seq 2), so the core runs
    # from seq 2 on; seq 0 is answered before the period is known
    ck("ticks             1201 (core 1199)" in co, "controller summary: 1201 ticks, 1199 in the core")
    print(f"figures: plant {s}; commands {len(bus.cmds)}; status {len(bus.status)}")


def case_rov_track_lockstep(ctl, plant, heap, ck, argv):
    if (rc := in_netns(argv)) is not None:
        sys.exit(rc)
    rov = os.path.join(ROOT, "config/vessels/rov_ukwial.toml")
    bus = Bus()
    c = start_controller(ctl, ["--lockstep", "--duration", "120"], rov)
    bus.pump(0.1)
    p = start_plant(plant, ["--lockstep", "--duration", "120"],
                    os.path.join(ROOT, "config/scenarios/rov_track_all.toml"))
    (co, ce, crc), (po, pe, prc) = pump_until_exit(bus, [c, p], 200)
    show("hf-controller", co, ce, crc)
    show("hf-plant", po, pe, prc)
    ck(crc == 0 and prc == 0, "both exit 0")
    s = plant_numbers(po)
    got = tuple(s.get(k) for k in ("received", "used", "missed", "late", "unmatched", "wrong_size"))
    ck(got == (1200, 1200, 0, 0, 0, 0), f"plant: 1200 commands used, none missed / late: {got}")
    ck("waypoints 1" in co and "refused inputs    set points 0, waypoints/track 0" in co,
       "the plant's waypoints and TRACK request accepted")
    st = [m for m in bus.status if m.seq >= 0]
    ck(st and st[-1].mode == bus.h.controller_status_t.MODE_TRACK, "status: TRACK mode")
    ck(st and all(m.alloc_method == bus.h.controller_status_t.ALLOC_WALSH for m in st),
       "status: Walsh allocation")
    legs = sorted({m.waypoint_index for m in st})
    ck(len(legs) >= 2, f"the track advances through waypoints {legs}")
    rat = ratings(rov)
    ck(all(cmd_within_ratings(x, rat) for x in bus.cmds), f"all {len(bus.cmds)} commands within ratings")
    vert = [i for i, r in enumerate(rat) if r[0] == "vertical"]
    ck(vert and any(any(abs(x.thrust_N[i]) > 1.0 for i in vert) for x in bus.cmds),
       f"the depth loop drives the vertical thrusters {vert}")


def case_sigterm_stops_thrust(ctl, plant, heap, ck, argv):
    if (rc := in_netns(argv)) is not None:
        sys.exit(rc)

    def act(bus, c, p):
        end = time.monotonic() + 60
        while time.monotonic() < end and sum(1 for x in bus.cmds if x.seq >= 0) < 300:
            bus.pump(0.05)
        c.send_signal(signal.SIGTERM)
        try:
            c.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pass
        bus.pump(0.5)
        p.send_signal(signal.SIGTERM)

    bus, (co, ce, crc), (po, pe, prc) = lockstep_run(ctl, plant, ck, 5000, actions=act)
    ck(crc == 0, f"controller exit 0 after SIGTERM: {crc}")
    ck("hf-controller summary" in co and re.search(r"ticks\s+\d+", co) is not None,
       "summary printed")
    ck("overruns" in co or "lockstep" in co, "summary has the timing / lockstep lines")
    ck(len(bus.cmds) > 300, f"{len(bus.cmds)} commands seen")
    last, before = bus.cmds[-1], bus.cmds[-2]
    ck(stop_cmd_ok(last), "last command: thrust 0, rpm 0, nothing enabled, finite angles, seq -1")
    ck(any(abs(x) > 1e3 for x in before.thrust_N), "the command before it was thrusting")
    ck(sum(1 for x in bus.cmds if x.seq == -1) == 1, "exactly one all-stop command")


def case_refused_set_point(ctl, plant, heap, ck, argv):
    if (rc := in_netns(argv)) is not None:
        sys.exit(rc)
    seen = {}

    def act(bus, c, p):
        end = time.monotonic() + 60
        while time.monotonic() < end and sum(1 for x in bus.cmds if x.seq >= 0) < 200:
            bus.pump(0.05)
        sp = bus.h.setpoint_t()
        sp.mode = bus.h.setpoint_t.MODE_DP
        sp.pos_ned_m = [10000.0, 0.0]
        sp.heading_rad = math.pi
        sp.depth_m = math.nan
        sp.max_speed = [math.nan] * 3
        bus.publish("HF_SETPOINT", sp)
        # wait (however long the machine takes) until the refusal shows, then 400 more ticks
        while time.monotonic() < end and not any(m.n_refused for m in bus.status):
            bus.pump(0.05)
        k = next((m.seq for m in bus.status if m.n_refused), None)
        seen["refused_at"] = k
        while (time.monotonic() < end and k is not None
               and max((m.seq for m in bus.status), default=0) < k + 400):
            bus.pump(0.05)
        c.send_signal(signal.SIGTERM)
        try:
            c.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pass
        p.send_signal(signal.SIGTERM)

    bus, (co, ce, crc), (po, pe, prc) = lockstep_run(ctl, plant, ck, 5000, actions=act)
    ck(crc == 0, f"controller exit 0 (SIGTERM): {crc}")
    ck("refused: set point: farther from the present control-point position" in ce,
       "the refusal is reported once on stderr")
    ck("refused inputs    set points 1, waypoints/track 0" in co, "summary: 1 set point refused")
    k = seen.get("refused_at")
    ck(k is not None, f"HF_STATUS n_refused became 1 at seq {k}")
    st = [m for m in bus.status if m.seq >= 0]
    ck(st and st[-1].n_refused == 1, f"HF_STATUS n_refused = {st[-1].n_refused if st else None}")
    # the old set point (the scenario's, BLS at the origin) stays: the reference stays near it
    late = [m for m in st if k is not None and m.seq > k]
    ck(len(late) >= 400 and all(math.hypot(m.ref_pose[0], m.ref_pose[1]) < 1.0 for m in late),
       f"reference pose stays at the previous set point (0, 0) over {len(late)} ticks after it")


def fault_scenario(d):
    """Env-I with a failure schedule: No.6 (index 5) fails at 100 s, power group 1 (No.1 + No.3,
    indices 0 and 2) is lost at 150 s. A scenario-file schedule, not HF_FAULT from the test, so
    the run does not depend on how fast the test publishes (the plant runs ~700x real time)."""
    with open(ENV1) as f:
        text = f.read()
    text = text.replace('vessel = "../vessels/', 'vessel = "' + os.path.join(ROOT, "config/vessels/"))
    text += ('\n[[failure]]\nat_s = 100.0\naction = "fail"\nthrusters = [6]\n'
             '\n[[failure]]\nat_s = 150.0\naction = "fail"\npower_group = 1\n')
    path = os.path.join(d, "env1_faults.toml")
    with open(path, "w") as f:
        f.write(text)
    return path


def case_thruster_fault(ctl, plant, heap, ck, argv):
    if (rc := in_netns(argv)) is not None:
        sys.exit(rc)
    FAILED, POWER_LOST = 1, 2
    with tempfile.TemporaryDirectory() as d:
        sc = fault_scenario(d)
        bus = Bus()
        c = start_controller(ctl, ["--lockstep", "--duration", "200"])
        bus.pump(0.1)
        p = start_plant(plant, ["--lockstep", "--duration", "200"], sc)
        (co, ce, crc), (po, pe, prc) = pump_until_exit(bus, [c, p], 200)
    show("hf-controller", co, ce, crc)
    show("hf-plant", po, pe, prc)
    ck(crc == 0 and prc == 0, "both exit 0")
    by_t = {x.meas_sim_time_us: x for x in bus.cmds if x.seq >= 0}
    rat = ratings(TANKER)
    for name, bit, idxs in (("No.6 failed", FAILED, [5]),
                            ("power group 1 lost", POWER_LOST, [0, 2])):
        first = next((m for m in bus.fb if all(m.fault_flags[i] & bit for i in idxs)), None)
        ck(first is not None, f"{name}: HF_THR_FB reports it on {idxs}")
        if first is None:
            continue
        t = first.sim_time_us
        before, same = by_t.get(t - 500000), by_t.get(t)
        ck(before is not None and any(abs(before.thrust_N[i]) > 1e3 for i in idxs),
           f"{name}: thrusting before ({[before.thrust_N[i] for i in idxs] if before else None} N)")
        ck(same is not None and all(same.thrust_N[i] == 0.0 and same.rpm[i] == 0.0
                                    and not (same.enabled_mask >> i) & 1 for i in idxs),
           f"{name}: the command answering the measurement right after that feedback "
           f"(t = {t / 1e6} s) has them at zero, disabled")
        after = [x for x in bus.cmds if x.seq >= 0 and x.meas_sim_time_us >= t]
        ck(all(x.thrust_N[i] == 0.0 for x in after for i in idxs),
           f"{name}: and all {len(after)} later commands")
        st = [m for m in bus.status if m.seq >= 0 and m.meas_sim_time_us == t]
        ck(st and all(not (st[0].available_mask >> i) & 1 for i in idxs),
           f"{name}: that tick's HF_STATUS available_mask excludes them")
    ck(all(cmd_within_ratings(x, rat) for x in bus.cmds), "all commands within ratings")
    ck("readiness changes 2" in co, "controller summary: 2 readiness changes")
    print(f"figures: plant {plant_numbers(po)}")


def case_realtime(ctl, plant, heap, ck, argv):
    if (rc := in_netns(argv)) is not None:
        sys.exit(rc)
    bus = Bus()
    c = start_controller(ctl, ["--rate-hz", "20", "--duration", "6"])
    bus.pump(0.3)
    p = start_plant(plant, ["--duration", "5"])
    (co, ce, crc), (po, pe, prc) = pump_until_exit(bus, [c, p], 60)
    show("hf-controller", co, ce, crc)
    show("hf-plant", po, pe, prc)
    ck(crc == 0 and prc == 0, "both exit 0")
    ck(re.search(r"jitter\s+p50 \d+ us, p99 \d+ us, max \d+ us", co) is not None,
       "summary: jitter p50 / p99 / max")
    ck(re.search(r"overruns\s+\d+", co) is not None, "summary: overruns")
    s = plant_numbers(po)
    ck(s.get("used", 0) > 0, f"the plant used the controller's commands ({s.get('used')})")
    st = bus.status
    ck(len(st) > 20, f"{len(st)} HF_STATUS messages")
    ck(all(m.seq == -1 and m.jitter_us >= 0 and m.jitter_max_us >= m.jitter_us for m in st),
       "real-time status: seq -1, jitter >= 0, jitter_max >= jitter")
    ck(all(b.jitter_max_us >= a.jitter_max_us and b.n_overruns >= a.n_overruns
           for a, b in zip(st, st[1:])), "jitter_max and overruns never decrease")
    rat = ratings(TANKER)
    ck(all(cmd_within_ratings(x, rat) for x in bus.cmds), "commands within ratings")
    ck(bus.cmds and stop_cmd_ok(bus.cmds[-1]), "last command: all stop")


def case_sigint_realtime(ctl, plant, heap, ck, argv):
    if (rc := in_netns(argv)) is not None:
        sys.exit(rc)
    bus = Bus()
    c = start_controller(ctl, ["--rate-hz", "50"])
    end = time.monotonic() + 30
    while time.monotonic() < end and len(bus.cmds) < 50:
        bus.pump(0.05)
    c.send_signal(signal.SIGINT)
    (co, ce, crc), = pump_until_exit(bus, [c], 20)
    show("hf-controller", co, ce, crc)
    ck(crc == 0, f"exit 0 after SIGINT: {crc}")
    ck("SIGINT: published the all-stop command" in ce, "stderr says so")
    ck(re.search(r"jitter\s+p50 \d+ us, p99 \d+ us, max \d+ us", co) is not None,
       "summary with the jitter percentiles")
    ck(len(bus.cmds) >= 50 and stop_cmd_ok(bus.cmds[-1]), "last command: all stop")
    ck(sum(1 for x in bus.cmds if x.seq == -1 and x.mode == 0 and x.enabled_mask == 0)
       == len(bus.cmds), "IDLE (no mission): every command is all-stop")


def case_realtime_not_permitted(ctl, plant, heap, ck, argv):
    import shutil
    if shutil.which("setpriv") is None or shutil.which("prlimit") is None:
        print("SKIP: needs setpriv and prlimit (util-linux)")
        sys.exit(77)
    drop = ["setpriv", "--bounding-set", "-sys_nice,-ipc_lock", "--inh-caps",
            "-sys_nice,-ipc_lock", "--", "prlimit", "--memlock=65536", "--rtprio=0"]
    p = run(drop + [ctl, "--vessel", TANKER, "--lcm-url", "memq://", "--rate-hz", "50",
                    "--duration", "0.3", "--quiet"])
    lines = [ln for ln in p.stderr.splitlines() if ln.startswith("hf-controller: real time:")]
    ck(p.returncode == 0, "exit 0: the loop runs anyway")
    ck(len(lines) == 1, f"exactly one line about real time: {lines}")
    ck(lines and "SCHED_FIFO not permitted (Operation not permitted)" in lines[0],
       "SCHED_FIFO refused, with the reason")
    ck(lines and "memory not locked (mlockall: " in lines[0], "mlockall refused, with the reason")
    m = re.search(r"ticks\s+(\d+) ", p.stdout)
    ck(m is not None and int(m.group(1)) > 0, "the loop ticked")


def heap_window(ck, co):
    m = re.search(r"heap calls\s+(\d+) in (\d+) steady-state ticks \(window complete; ticks "
                  r"(\d+)\.\.(\d+)\); (\d+) since start", co)
    ck(m is not None, "summary has the complete heap window")
    if m:
        n, ticks, t0, t1, total = (int(x) for x in m.groups())
        print(f"figures: heap calls {n} over {ticks} ticks ({t0}..{t1}); {total} since start")
        ck(ticks == 10000, "window of 10^4 ticks")
        ck(n == 0, f"zero heap calls in the window (got {n})")
        ck(total > 100, f"the counter sees the start-up allocations of LCM/glib ({total})")


def case_heap_steady_state(ctl, plant, heap, ck, argv):
    if (rc := in_netns(argv)) is not None:
        sys.exit(rc)
    # 100 warm-up ticks + 10^4 counted ticks at 0.5 s = 5050 s of simulated time
    c = start_controller(heap, ["--lockstep", "--duration", "5100"])
    p = start_plant(plant, ["--lockstep", "--duration", "5100"])
    po, pe = p.communicate(timeout=250)
    co, ce = c.communicate(timeout=30)
    show("hf-controller-heapcount", co, c.early_err + ce, c.returncode)
    show("hf-plant", po, pe, p.returncode)
    ck(c.returncode == 0 and p.returncode == 0, "both exit 0")
    heap_window(ck, co)
    s = plant_numbers(po)
    ck(s.get("missed") == 0 and s.get("used") == s.get("measurements", 0) - 1,
       f"every measurement answered: {s}")


def case_heap_steady_state_realtime(ctl, plant, heap, ck, argv):
    if (rc := in_netns(argv)) is not None:
        sys.exit(rc)
    rov = os.path.join(ROOT, "config/vessels/rov_ukwial.toml")
    # 1 kHz for 25 s; the window starts after 3000 ticks (3 s: the plant, started 0.3 s after
    # the controller, has published on every channel by then) and needs 10^4 more: releases
    # skipped by overruns on a loaded machine leave a wide margin
    env = dict(os.environ, HF_HEAP_WARMUP_TICKS="3000")
    c = subprocess.Popen([heap, "--vessel", rov, "--lcm-url", URL, "--rate-hz", "1000",
                          "--duration", "25", "--quiet"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    time.sleep(0.3)
    p = start_plant(plant, ["--duration", "24"],
                    os.path.join(ROOT, "config/scenarios/rov_track_all.toml"))
    po, pe = p.communicate(timeout=120)
    co, ce = c.communicate(timeout=60)
    show("hf-controller-heapcount", co, ce, c.returncode)
    show("hf-plant", po, pe, p.returncode)
    ck(c.returncode == 0 and p.returncode == 0, "both exit 0")
    m = re.search(r"received\s+meas (\d+), feedback (\d+)", co)
    ck(m is not None and int(m.group(1)) > 100 and int(m.group(2)) > 100,
       f"LCM traffic during the run: {m.groups() if m else None}")
    heap_window(ck, co)


CASES = {name[5:]: fn for name, fn in globals().items() if name.startswith("case_")}


def main():
    if len(sys.argv) != 5 or sys.argv[4] not in CASES:
        print(__doc__)
        return 2
    ctl, plant, heap, case = sys.argv[1:5]
    ck = Check()
    CASES[case](ctl, plant, heap, ck, sys.argv)
    print(f"{case}: {'FAILED' if ck.fails else 'passed'} ({ck.fails} failures)")
    return 1 if ck.fails else 0


if __name__ == "__main__":
    sys.exit(main())
