#!/usr/bin/env python3
"""End-to-end tests of hf-plant's drive emulation over CAN and its LCM reliability options
(docs/can-drives.md, docs/scenarios.md), one CTest test per case:

  cli              the new flags: bad values and bad combinations refused (exit 2), --help lists
                   them, --can on a missing interface fails with a clear message (exit 1),
                   --max-missed N stops lockstep after N timeouts (0: never)
  drop_meas        --drop-meas: exactly the measurements an independent mt19937_64 model of the
                   documented draw says are dropped, over LCM in lockstep; the others unchanged;
                   the plant does not wait for answers to dropped ones
  cmd_timeout      --cmd-timeout in lockstep (simulated time, exact): no command for S s ramps
                   every thruster to zero, the next command resumes; the ramp starts no earlier
  cmd_timeout_realtime  the same in real time: ramp start and end read from the plant's notes,
                   bounds that load cannot break
  can_lockstep     --can on the AF_UNIX test bus in lockstep, this script as the controller
                   (frames built with cantools from can/holdfast.dbc and a CRC-8 of its own): a
                   corrupted, a replayed, an out-of-rating and a repeated frame refused and
                   counted per drive and reason, the last valid command kept; one drive's
                   commands stop: its watchdog ramps it to zero and a new sequence resumes it;
                   feedback frames decode with cantools, CRC and counters right, fault bits of the
                   injected failure, a drive with lost feedback goes silent; no HF_THR_FB on LCM
  can_realtime     --can in real time: frames apply as they come (counts, no refusals)

usage: test_plant_reliability.py HF_PLANT CASE   (PYTHONPATH must hold the generated types)
Network: every LCM case runs inside `unshare -n` (loopback only, multicast routed to lo) with
ttl=0, as tests/plant_app/test_plant_app.py does; the CAN test bus is an abstract AF_UNIX
socket, private to that network namespace too.
"""
import json
import math
import os
import re
import select
import socket
import struct
import subprocess
import sys
import tempfile
import time

import cantools
import lcm

import holdfast

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
from test_plant_app import Check, in_netns, read_csv, run, summary_numbers  # noqa: E402

URL = "udpm://239.255.76.67:7667?ttl=0"
ROV = os.path.join(HERE, "data/can_rov.toml")
TANKER = os.path.join(HERE, "data/lockstep_tanker.toml")
DBC = cantools.database.load_file(os.path.join(ROOT, "can/holdfast.dbc"), strict=True)
N_ROV = 6
PERIOD = 0.1  # can_rov.toml meas_period_s
SEED_ROV = 7  # can_rov.toml seed


# ---- independent references -------------------------------------------------------------------
sys.path.insert(0, os.path.join(ROOT, "can"))
from e2e_ref import frame_crc  # noqa: E402


class MT19937_64:
    """std::mt19937_64 (C++11 [rand.predef]), written out from the standard's parameters."""
    N, M, MASK = 312, 156, (1 << 64) - 1

    def __init__(self, seed):
        self.mt = [seed & self.MASK]
        for i in range(1, self.N):
            p = self.mt[-1]
            self.mt.append((6364136223846793005 * (p ^ (p >> 62)) + i) & self.MASK)
        self.i = self.N

    def __call__(self):
        if self.i >= self.N:
            for k in range(self.N):
                y = (self.mt[k] & 0xFFFFFFFF80000000) | (self.mt[(k + 1) % self.N] & 0x7FFFFFFF)
                v = self.mt[(k + self.M) % self.N] ^ (y >> 1)
                self.mt[k] = v ^ 0xB5026F5AA96619E9 if y & 1 else v
            self.i = 0
        y = self.mt[self.i]
        self.i += 1
        y ^= (y >> 29) & 0x5555555555555555
        y ^= (y << 17) & 0x71D67FFFEDA60000
        y ^= (y << 37) & 0xFFF7EEE000000000
        y ^= y >> 43
        return y & self.MASK


def _check_mt():
    g = MT19937_64(5489)  # the standard: the 10000th value of a default-constructed engine
    for _ in range(9999):
        g()
    assert g() == 9981545732273789042


_check_mt()


def thruster_ref(n_rps, thrust_N, t_start, t_end, setpoint, k, rating_fwd, rating_rev,
                 rate_rps_s=50.0, tau_s=0.15, dt=0.01):
    """The plant's thruster model as docs/plant-model.md states it, stepped as the plant steps
    it (dt, the set point of each sub-step taken at its start): the shaft speed moves toward
    sign(T) sqrt(|T| / k) at most rate_rps_s * dt per step, the thrust lags k n|n| (within the
    rating) by the exact first-order factor 1 - exp(-dt / tau). ROV defaults (3000 rpm/s,
    0.15 s). Returns {t: thrust} at every 0.1 s."""
    out = {}
    steps = int(round((t_end - t_start) / dt))
    for j in range(steps):
        t = t_start + j * dt
        sp = setpoint(t)
        nc = math.copysign(math.sqrt(abs(sp) / k), sp)
        n_rps += max(-rate_rps_s * dt, min(rate_rps_s * dt, nc - n_rps))
        ts = max(-rating_rev, min(rating_fwd, k * n_rps * abs(n_rps)))
        thrust_N += (ts - thrust_N) * (1.0 - math.exp(-dt / tau_s))
        if (j + 1) % 10 == 0:
            out[round(t + dt, 6)] = thrust_N
    return out


def ramp_setpoint(t0_N, t_ramp_s, rate_N_s):
    """docs/can-drives.md: T(t) = sign(T0) max(0, |T0| - rate (t - t_ramp)) from t_ramp on."""
    return lambda t: t0_N if t < t_ramp_s - 1e-12 else math.copysign(
        max(0.0, abs(t0_N) - rate_N_s * (t - t_ramp_s)), t0_N)


ROV_K = [1.2, 1.2, 1.2, 1.2, 0.8, 0.8]
ROV_RATING = [750.0, 750.0, 750.0, 750.0, 500.0, 500.0]


def check_ramp(ck, col, at, i, t0_N, t_ramp, ramp_time, t_from, t_to, what):
    """The truth's thrust of thruster i from t_from to t_to against thruster_ref() driven by the
    documented ramp (start t_ramp, rate rating / ramp_time) from the truth's state at t_from."""
    r0 = at[round(t_from, 6)]
    ref = thruster_ref(r0[col[f"thr{i}_rpm"]] / 60.0, r0[col[f"thr{i}_thrust_N"]], t_from, t_to,
                       ramp_setpoint(t0_N, t_ramp, ROV_RATING[i] / ramp_time), ROV_K[i],
                       ROV_RATING[i], ROV_RATING[i])
    err = max(abs(at[t][col[f"thr{i}_thrust_N"]] - v) for t, v in ref.items())
    ck(err < 0.005 * abs(t0_N) + 0.5,
       f"{what} thruster {i}: {t0_N:.0f} N ramped from {t_ramp:.2f} s at "
       f"{ROV_RATING[i] / ramp_time:.0f} N/s, truth = documented thruster dynamics within "
       f"{err:.3f} N ({t_from:.1f}..{t_to:.1f} s; {ref[round(t_to, 6)]:.1f} N at {t_to:.1f} s)")


def predicted_drops(seed, n, fraction):
    """The documented draw (docs/scenarios.md): one 64-bit value per measurement from
    mt19937_64(seed ^ 0x9E3779B97F4A7C15); dropped when (x >> 11) * 2^-53 < fraction."""
    g = MT19937_64(seed ^ 0x9E3779B97F4A7C15)
    return {k for k in range(n) if (g() >> 11) * 2.0 ** -53 < fraction}


# ---- the CAN test bus ---------------------------------------------------------------------------
def can_frame(can_id, data):
    return struct.pack("=IB3x8s", can_id, len(data), bytes(data).ljust(8, b"\0"))


def seal(can_id, payload):
    """Set byte 7 to the E2E CRC over the data ID (id low, id high) and bytes 0..6."""
    b = bytearray(payload)
    b[7] = frame_crc(can_id, b)
    return bytes(b)


def thr_cmd(i, thrust_N, counter, angle=0.0):
    msg = DBC.get_message_by_name(f"ThrCmd{i:02d}")
    data = msg.encode({"SpMode": 0, "ThrustSp": thrust_N, "AngleSp": angle, "Enable": 1,
                       "CtrlMode": 1, "Counter": counter, "CRC": 0}, strict=True)
    return msg.frame_id, seal(msg.frame_id, data)


def heartbeat(counter, n=N_ROV):
    msg = DBC.get_message_by_name("CtrlHeartbeat")
    data = msg.encode({"EnabledMask": (1 << n) - 1, "AvailableMask": (1 << n) - 1,
                       "CtrlMode": 1, "Health": 0, "NThrusters": n, "Counter": counter,
                       "CRC": 0}, strict=True)
    return msg.frame_id, seal(msg.frame_id, data)


class Bus:
    """The controller's end of hf-plant's `--can unix:NAME` test bus (plant_sim/app/can_io.hpp).
    A datagram queue holds net.unix.max_dgram_qlen frames (10 by default); the frames of one
    period (6 ThrFb + 6 DrvStatus) need more, so it is raised in this private namespace."""

    def __init__(self, name):
        try:
            with open("/proc/sys/net/unix/max_dgram_qlen", "w") as f:
                f.write("512")
        except OSError as e:
            print(f"note: cannot raise net.unix.max_dgram_qlen ({e})")
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self.sock.bind(f"\0hf-can-{name}-ctrl")
        self.sock.setblocking(False)
        self.peer = f"\0hf-can-{name}-drives"

    def send(self, can_id, data):
        try:
            self.sock.sendto(can_frame(can_id, data), self.peer)
        except (ConnectionRefusedError, FileNotFoundError):
            pass  # the plant has gone (after its last measurement): lost on the wire

    def recv_all(self):
        out = []
        while True:
            try:
                raw = self.sock.recv(64)
            except BlockingIOError:
                return out
            can_id, dlc, data = struct.unpack("=IB3x8s", raw)
            out.append((can_id, data[:dlc]))


def command_msg(seq, thrust):
    c = holdfast.thruster_command_t()
    c.timestamp_us = int(time.time() * 1e6)
    c.seq = seq
    c.meas_sim_time_us = int(round(seq * PERIOD * 1e6))
    c.n_thrusters = N_ROV
    c.mode = holdfast.thruster_command_t.MODE_DP
    c.thrust_N = list(thrust) + [0.0] * (16 - len(thrust))
    c.rpm = [math.nan] * 16
    c.angle_rad = [0.0] * 16
    c.enabled_mask = (1 << N_ROV) - 1
    return c.encode()


def serve(lc, plant, on_meas, quiet_s=2.0):
    """Handle LCM (calling on_meas(measurement) for each HF_MEAS) until the plant has exited
    and the traffic is quiet."""
    lc.subscribe("HF_MEAS", lambda _c, d: on_meas(holdfast.measurement_t.decode(d)))
    last = time.monotonic()
    while True:
        r, _, _ = select.select([lc.fileno()], [], [], 0.05)
        if r:
            lc.handle()
            last = time.monotonic()
        elif plant.poll() is not None and time.monotonic() - last > 0.3:
            return
        if time.monotonic() - last > 60.0:
            plant.kill()
            return


def start(args):
    print("$ " + " ".join(args))
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish(p):
    out, err = p.communicate(timeout=120)
    print(f"  exit {p.returncode}")
    for line in (out + err).splitlines()[:60]:
        print("  | " + line)
    return out, err


# ---- cases --------------------------------------------------------------------------------------
def case_cli(plant, ck):
    bad = [
        (["--drop-meas", "1"], "'--drop-meas' must be a number in [0, 1), got '1'"),
        (["--drop-meas", "-0.1"], "'--drop-meas' must be a number in [0, 1)"),
        (["--cmd-timeout", "0"], "'--cmd-timeout' must be a number > 0"),
        (["--ramp-time", "nan"], "'--ramp-time' must be a number > 0"),
        (["--can", "vcan0", "--can-counter-tolerance", "15"],
         "'--can-counter-tolerance' must be an integer 0..14, got '15'"),
        (["--can", "vcan0", "--can-repeat-tolerance", "x"], "must be an integer 0..15"),
        (["--can", "vcan0", "--can-heartbeat-timeout", "-1"],
         "'--can-heartbeat-timeout' must be a number >= 0"),
        (["--can-watchdog", "1"], "the --can-* options need --can IFACE"),
        (["--can", "vcan0", "--open-loop"], "--can and --open-loop exclude each other"),
        (["--can", "vcan0", "--cmd-timeout", "2"], "--cmd-timeout is for LCM commands"),
        (["--can", ""], "'--can' needs a non-empty value"),
        (["--summary-json"], "'--summary-json' needs a value"),
    ]
    for extra, msg in bad:
        p = run([plant, "--scenario", ROV, "--lcm-url", "memq://"] + extra)
        ck(p.returncode == 2 and msg in p.stderr, f"{' '.join(extra)!r}: exit 2, '{msg}'")
    p = run([plant, "--scenario", ROV, "--max-missed", "-1"])
    ck(p.returncode == 2 and "'--max-missed' must be an integer >= 0, got '-1'" in p.stderr,
       "--max-missed -1 refused")
    # lockstep with nobody answering (memq: in-process): --max-missed 3 stops after 3 timeouts,
    # 0 never stops (every period missed)
    p = run([plant, "--scenario", ROV, "--lockstep", "--lcm-url", "memq://", "--reply-timeout",
             "0.01", "--max-missed", "3"])
    ck(p.returncode == 3 and "3 consecutive timeouts: no controller" in p.stderr and
       summary_numbers(p.stdout).get("missed") == 3, "--max-missed 3: exit 3 after 3 timeouts")
    p = run([plant, "--scenario", ROV, "--lockstep", "--lcm-url", "memq://", "--reply-timeout",
             "0.01", "--max-missed", "0", "--duration", "2"])
    ck(p.returncode == 0 and summary_numbers(p.stdout).get("missed") == 20,
       "--max-missed 0: never stops, 20 periods missed in 2 s")
    p = run([plant, "--help"])
    for flag in ("--max-missed", "--can IFACE", "--can-watchdog", "--can-counter-tolerance",
                 "--can-repeat-tolerance", "--can-heartbeat-timeout", "--cmd-timeout",
                 "--drop-meas", "--ramp-time", "--summary-json"):
        ck(flag in p.stdout, f"--help lists {flag}")
    p = run([plant, "--scenario", ROV, "--lockstep", "--lcm-url", "memq://", "--can",
             "hfnosuchcan9"])
    ck(p.returncode == 1 and "cannot open CAN interface 'hfnosuchcan9'" in p.stderr,
       "--can on a missing interface: exit 1, named")
    p = run([plant, "--scenario", ROV, "--lockstep", "--lcm-url", "memq://", "--can", "unix:"])
    ck(p.returncode == 1 and "needs a name" in p.stderr, "--can unix: without a name refused")


def case_drop_meas(plant, ck, argv):
    rc = in_netns(argv)
    if rc is not None:
        sys.exit(rc)
    frac = 0.25
    n = 31  # 3 s / 0.1 s + 1
    want = predicted_drops(SEED_ROV, n, frac)
    print(f"model: drop {sorted(want)} ({len(want)} of {n})")
    ck(0 < len(want) < n, "the model drops some, not all")
    # Lockstep against this script answering every measurement it gets (zero thrust): the
    # handshake paces the plant, so no datagram is lost to a burst, and the runs are
    # deterministic, with and without drops.
    got = {}
    for drop in (0.0, frac):
        with tempfile.TemporaryDirectory() as d:
            js = os.path.join(d, "s.json")
            lc = lcm.LCM(URL)
            seen = {}

            def on_meas(m, lc=lc, seen=seen):
                seen[m.seq] = (m.pos_ned_m[0], m.pos_ned_m[1], m.heading_rad)
                lc.publish("HF_CMD", command_msg(m.seq, [0.0] * N_ROV))
            p = start([plant, "--scenario", ROV, "--lockstep", "--lcm-url", URL,
                       "--reply-timeout", "5", "--drop-meas", str(drop), "--summary-json", js])
            serve(lc, p, on_meas)
            out, _ = finish(p)
            ck(p.returncode == 0, f"lockstep --drop-meas {drop}: exit 0")
            with open(js) as f:
                got[drop] = (seen, out, json.load(f))
    seen0, _, s0 = got[0.0]
    seen, out, s = got[frac]
    ck(sorted(seen0) == list(range(n)) and s0["meas_dropped"] == 0,
       f"--drop-meas 0: all {n} published")
    ck(set(range(n)) - set(seen) == want, f"dropped exactly the model's set: "
       f"{sorted(set(range(n)) - set(seen))}")
    ck(all(seen[k] == seen0[k] for k in seen), "published measurements identical to the run "
       "without drops (the sensor noise stream does not depend on the drops)")
    m = re.search(r"measurements\s+(\d+), dropped (\d+) at random \(--drop-meas 0.25\)", out)
    ck(m is not None and (int(m.group(1)), int(m.group(2))) == (n, len(want)),
       f"summary: measurements {n}, dropped {len(want)}")
    ck(s["meas_dropped"] == len(want) and s["measurements"] == n, "JSON: measurements, dropped")
    # the plant does not wait for an answer to a measurement it dropped
    ck(s["missed"] == 0, f"no reply timeout for a dropped measurement: missed {s['missed']}")
    ck(s["commands_used"] == n - 1 - len(want - {n - 1}),
       f"every published measurement but the last answered and used: {s['commands_used']}")


def rows_by_t(header, rows):
    col = {name: i for i, name in enumerate(header)}
    return col, {round(r[col["t_s"]], 6): r for r in rows}


def case_cmd_timeout(plant, ck, argv):
    rc = in_netns(argv)
    if rc is not None:
        sys.exit(rc)
    thrust = [300.0, -200.0, 250.0, -150.0, 100.0, -80.0]
    S, RAMP = 0.3, 0.5
    with tempfile.TemporaryDirectory() as d:
        out_csv, js = os.path.join(d, "t.csv"), os.path.join(d, "s.json")
        lc = lcm.LCM(URL)

        def on_meas(m):
            if not 10 <= m.seq <= 17:  # the controller is away for 8 measurements
                lc.publish("HF_CMD", command_msg(m.seq, thrust))
        p = start([plant, "--scenario", ROV, "--lockstep", "--lcm-url", URL, "--reply-timeout",
                   "0.5", "--cmd-timeout", str(S), "--ramp-time", str(RAMP), "--csv", out_csv,
                   "--summary-json", js])
        serve(lc, p, on_meas)
        out, err = finish(p)
        ck(p.returncode == 0, "lockstep --cmd-timeout: exit 0")
        header, rows = read_csv(out_csv)
        with open(js) as f:
            s = json.load(f)
    col, at = rows_by_t(header, rows)
    ck((s["cmd_timeouts"], s["cmd_resumes"], s["missed"]) == (1, 1, 8),
       f"JSON: 1 ramp, 1 resume, 8 missed: {s['cmd_timeouts']}, {s['cmd_resumes']}, "
       f"{s['missed']}")
    ck("command timeout   0.300 s: ramps to zero 1, resumed 1" in out, "summary line")
    # the last command answers seq 9, taken at t = 0.9 s: the ramp starts at 1.2 s
    m = re.search(r"t=([\d.]+) s: no HF_CMD for 0\.300 s: every thruster ramps to zero", err)
    ck(m is not None and abs(float(m.group(1)) - 1.2) < 1e-6, f"ramp starts at 1.2 s: {m and m.group(1)}")
    for i, t0 in enumerate(thrust):
        th = [at[round(0.1 * k, 6)][col[f"thr{i}_thrust_N"]] for k in range(31)]
        ck(all(abs(th[k + 1]) <= abs(th[k]) + 1e-9 for k in range(12, 18)),
           f"thruster {i}: |thrust| never rises during the ramp")
        if i == 2:
            continue  # fails at 1.0 s (can_rov.toml)
        # held (steady after 0.8 s: 0.15 s lag, 3000 rpm/s) until the ramp starts at 1.2 s
        ck(all(abs(th[k] - t0) < 0.02 * abs(t0) for k in range(10, 13)),
           f"thruster {i}: {t0:.0f} N held up to 1.2 s ({th[12]:.1f} N)")
        # from 1.0 s to the controller's return (its answer to seq 18 applies from 1.8 s)
        check_ramp(ck, col, at, i, t0, 1.2, RAMP, 1.0, 1.8, "--cmd-timeout")
        ck(all(abs(th[k] - t0) < 0.02 * abs(t0) for k in range(28, 31)),
           f"thruster {i}: back to {t0:.0f} N after the controller returns ({th[30]:.1f} N)")
    f0 = [int(at[round(0.1 * k, 6)][col["thr0_faults"]]) for k in range(31)]
    ck(all(f0[k] & 32 for k in range(11, 19)) and not f0[9] & 32 and not f0[20] & 32,
       "FAULT_NO_COMMAND while the controller is away only")


def case_cmd_timeout_realtime(plant, ck, argv):
    rc = in_netns(argv)
    if rc is not None:
        sys.exit(rc)
    thrust = [300.0, -200.0, 250.0, -150.0, 100.0, -80.0]
    S, RAMP = 0.3, 0.5
    with tempfile.TemporaryDirectory() as d:
        out_csv = os.path.join(d, "t.csv")
        lc = lcm.LCM(URL)

        def on_meas(m):
            if not 8 <= m.seq <= 24:  # away from measurement 8 to 24 (1.7 s)
                lc.publish("HF_CMD", command_msg(m.seq, thrust))
        p = start([plant, "--scenario", ROV, "--lcm-url", URL, "--cmd-timeout", str(S),
                   "--ramp-time", str(RAMP), "--duration", "3.5", "--csv", out_csv])
        serve(lc, p, on_meas)
        out, err = finish(p)
        ck(p.returncode == 0, "real time --cmd-timeout: exit 0")
        header, rows = read_csv(out_csv)
    col, at = rows_by_t(header, rows)
    # Under load a reply can be late enough for an extra ramp and resume before the outage;
    # during it there is no command at all, so its ramp is the last one starting before 2.5 s
    # and it ends with the first resume after that.
    ramps = [float(x) for x in
             re.findall(r"t=([\d.]+) s: no HF_CMD for 0\.300 s: every thruster ramps", err)]
    backs = [float(x) for x in re.findall(r"t=([\d.]+) s: HF_CMD again: command timeout over", err)]
    t_ramp = max([t for t in ramps if t < 2.5], default=None)
    t_back = min([t for t in backs if t_ramp is not None and t > t_ramp], default=None)
    ck(t_ramp is not None and t_back is not None, f"ramp and resume reported: {ramps}, {backs}")
    if t_ramp is None or t_back is None:
        return
    m = re.search(r"command timeout   0\.300 s: ramps to zero (\d+), resumed (\d+)", out)
    ck(m is not None and int(m.group(1)) == len(ramps) >= 1 and int(m.group(2)) == len(backs),
       f"summary counts every ramp and resume: {m and m.groups()}")
    # the answer to seq 7 (measured at 0.7 s) cannot apply before 0.7 s, the answer to seq 25
    # not before 2.5 s: bounds that any delay keeps
    ck(t_ramp >= 0.7 + S - 1e-9, f"ramp no earlier than the last answered measurement + S: "
       f"{t_ramp}")
    ck(t_back >= 2.5 - 1e-9, f"resume no earlier than the first answer after the outage: {t_back}")
    for i, t0 in enumerate(thrust):
        # zero set point at most |T0| / rate after the ramp started; then 0.9 s for the
        # shaft (3000 rpm/s) and the lag (0.15 s) to bring the actual thrust below 1 %
        t_zero = t_ramp + abs(t0) / (750.0 / RAMP if i < 4 else 500.0 / RAMP)
        ks = [k for k in range(36) if t_zero + 0.9 <= 0.1 * k <= t_back + 1e-9]
        ck(all(abs(at[round(0.1 * k, 6)][col[f"thr{i}_thrust_N"]]) < 0.01 * abs(t0) for k in ks),
           f"thruster {i}: below 1 % of {t0:.0f} N from {t_zero + 0.9:.2f} s to {t_back:.2f} s "
           f"({len(ks)} rows)")
    print("summary numbers:", summary_numbers(out))


def decode_feedback(frames, ck, state):
    """Check and decode drive frames with cantools and this script's CRC; per identifier the
    counter must step +1 mod 16."""
    out = []
    for can_id, data in frames:
        msg = DBC.get_message_by_frame_id(can_id)
        if len(data) != 8 or data[7] != frame_crc(can_id, data):
            state["bad_crc"] += 1
            continue
        sig = msg.decode(data, decode_choices=False)
        last = state["counter"].get(can_id)
        if last is not None and sig["Counter"] != (last + 1) % 16:
            state["bad_counter"] += 1
        state["counter"][can_id] = sig["Counter"]
        out.append((msg.name, sig))
    return out


def case_can_lockstep(plant, ck, argv):
    rc = in_netns(argv)
    if rc is not None:
        sys.exit(rc)
    thrust = [300.0, -200.0, 250.0, -150.0, 100.0, -80.0]
    name = f"t{os.getpid()}"
    bus = Bus(name)
    fb_state = {"bad_crc": 0, "bad_counter": 0, "counter": {}}
    fb = []  # (t, frame name, signals)
    lcm_fb = []
    with tempfile.TemporaryDirectory() as d:
        out_csv, js = os.path.join(d, "t.csv"), os.path.join(d, "s.json")
        lc = lcm.LCM(URL)
        lc.subscribe("HF_THR_FB", lambda _c, data: lcm_fb.append(1))
        counter = [0] * N_ROV
        hb = [0]
        sent = {}

        def on_meas(m):
            k = m.seq
            # the frames waiting now are the feedback of the period that ended at k * T
            for nm, sig in decode_feedback(bus.recv_all(), ck, fb_state):
                fb.append((round(k * PERIOD, 6), nm, sig))
            bus.send(*heartbeat(hb[0]))
            hb[0] = (hb[0] + 1) % 16
            for i in range(N_ROV):
                if i == 1 and 10 <= k < 20:
                    continue  # drive 1's commands stop for 10 periods
                if i == 1 and k == 20:
                    counter[1] = 4  # a restarted sender: another counter (9, its last
                    # accepted one, would be a replay of the last frame and stays refused)
                fid, data = thr_cmd(i, thrust[i], counter[i])
                if i == 0 and k == 3:  # a corrupted copy first: CRC refused
                    bad = bytearray(data)
                    bad[7] ^= 0x55
                    bus.send(fid, bytes(bad))
                if i == 0 and k == 7:  # beyond the 750 N rating instead of the genuine frame
                    fid, data = thr_cmd(0, 900.0, counter[0])
                bus.send(fid, data)
                sent[(i, k)] = data
                if i == 0 and k == 5:  # the frame of k = 2 replayed after the genuine one
                    bus.send(fid, sent[(0, 2)])
                if i == 0 and k == 8:  # the same frame twice
                    bus.send(fid, data)
                counter[i] = (counter[i] + 1) % 16
            # the HF_CMD barrier after the frames; its set points are absurd and must not apply
            lc.publish("HF_CMD", command_msg(k, [5000.0] * N_ROV))
        p = start([plant, "--scenario", ROV, "--lockstep", "--lcm-url", URL, "--can",
                   f"unix:{name}", "--ramp-time", "0.5", "--csv", out_csv, "--summary-json", js])
        serve(lc, p, on_meas)
        out, err = finish(p)
        ck(p.returncode == 0, "lockstep over CAN: exit 0")
        header, rows = read_csv(out_csv)
        with open(js) as f:
            s = json.load(f)
    can = s["can"]
    drv = can["drives"]
    print("drive 0:", drv[0])
    print("drive 1:", drv[1])
    ck(abs(can["watchdog_s"] - 0.3) < 1e-12 and abs(can["heartbeat_timeout_s"] - 0.3) < 1e-12,
       "default watchdog and heartbeat timeout: 3 measurement periods (0.3 s)")
    r0 = drv[0]["refused_by_reason"]
    ck((r0["crc"], r0["sequence"], r0["limit"], r0["repeat"]) == (1, 1, 1, 1) and
       drv[0]["refused"] == 4, f"drive 0: crc, replay (sequence), limit, repeat refused once "
       f"each: {r0}")
    ck(drv[0]["accepted"] == 29 and drv[0]["lost"] == 0,
       f"drive 0: the 29 genuine frames accepted, none lost: {drv[0]['accepted']}, "
       f"{drv[0]['lost']}")
    ck((drv[1]["watchdog_trips"], drv[1]["resumes"], drv[1]["accepted"], drv[1]["refused"]) ==
       (1, 1, 20, 0), f"drive 1: watchdog once, resumed once, 20 accepted, none refused")
    ck(all(d["accepted"] == 30 and d["refused"] == 0 and d["watchdog_trips"] == 0
           for d in drv[2:]), "drives 2..5: every command accepted, no watchdog")
    ck(can["bus"]["heartbeats"] == 30 and can["bus"]["foreign"] == 0 and
       can["bus"]["heartbeat_losses"] == 0, f"bus: 30 heartbeats, nothing foreign: {can['bus']}")
    ck(re.search(r"CAN drive 0\s+accepted 29, refused 4 \(length 0 id 0 crc 1 range 0 limit 1 "
                 r"repeat 1 sequence 1\)", out) is not None, "summary: drive 0's line")
    ck(s["commands_used"] == 30 and s["missed"] == 0, "HF_CMD as the barrier: 30 used, 0 missed")
    ck(not lcm_fb, f"no HF_THR_FB on LCM with --can ({len(lcm_fb)})")

    col, at = rows_by_t(header, rows)
    th = {i: [at[round(0.1 * k, 6)][col[f"thr{i}_thrust_N"]] for k in range(31)] for i in range(6)}
    if os.environ.get("HF_DEBUG"):
        for k in range(31):
            print(k, [round(th[i][k], 1) for i in range(6)],
                  [int(at[round(0.1 * k, 6)][col[f"thr{i}_faults"]]) for i in range(6)])
    # (from 1.0 s on: the thrust has settled within 2 % after the start from rest)
    ck(all(abs(th[0][k] - 300.0) < 6.0 for k in range(10, 31)),
       "thruster 0 keeps 300 N through the refused frames (not the 900 N, not HF_CMD's 5000 N)")
    # drive 1: last command at 0.9 s, watchdog 0.3 s: ramp from 1.2 s at 750 N / 0.5 s (zero
    # set point at 1.2 + 200 / 1500 = 1.333 s), until its commands return at 2.0 s
    ck(all(abs(th[1][k] + 200.0) < 4.0 for k in range(10, 13)), "thruster 1 at -200 N until 1.2 s")
    check_ramp(ck, col, at, 1, -200.0, 1.2, 0.5, 1.0, 2.0, "CAN watchdog:")
    ck(abs(th[1][30] + 200.0) < 4.0, f"thruster 1 back at -200 N 1 s after its commands return "
       f"({th[1][30]:.1f} N)")
    f1 = [int(at[round(0.1 * k, 6)][col["thr1_faults"]]) for k in range(31)]
    ck(all(f1[k] & 32 for k in range(13, 21)) and not any(f1[k] & 32 for k in range(5, 12)) and
       not f1[25] & 32, "thruster 1: NO_COMMAND in the truth while its watchdog ramps only")
    # feedback frames
    ck(fb_state["bad_crc"] == 0 and fb_state["bad_counter"] == 0,
       "every feedback/status frame: CRC right, counter +1 mod 16 per identifier")
    thr_fb = [(t, s_) for t, nm, s_ in fb if nm.startswith("ThrFb")]
    per = {i: [(t, s_) for t, nm, s_ in fb if nm == f"ThrFb{i:02d}"] for i in range(6)}
    ck(all(len(per[i]) == 30 for i in range(5)) and len(per[5]) == 20,
       f"ThrFb: 30 per drive, 20 from the drive whose feedback is lost at 2.0 s: "
       f"{[len(per[i]) for i in range(6)]}")
    ck(len(thr_fb) == 170, f"170 ThrFb frames in all ({len(thr_fb)})")
    est = [s_["ThrustEst"] for t, s_ in per[0] if t >= 1.0]
    ck(all(abs(e - 300.0) <= 4.0 for e in est), "ThrFb00 ThrustEst ~ 300 N (4 N steps)")
    failed = [(t, int(s_["Faults"]) & 1) for t, s_ in per[2]]
    ck(all(f == (1 if t >= 1.1 - 1e-9 else 0) for t, f in failed),
       "ThrFb02: FAILED exactly from the feedback after the 1.0 s failure")
    nocmd = [t for t, s_ in per[1] if int(s_["Faults"]) & 32]
    ck(nocmd and min(nocmd) >= 1.2 and max(nocmd) <= 2.0,
       f"ThrFb01: NO_COMMAND while ramping ({min(nocmd) if nocmd else None}.."
       f"{max(nocmd) if nocmd else None} s)")
    bad0 = [t for t, s_ in per[0] if int(s_["Faults"]) & 16]
    ck(0.8 in bad0, f"ThrFb00: BAD_COMMAND after the refused out-of-rating frame ({bad0})")
    st = {i: [(t, s_) for t, nm, s_ in fb if nm == f"DrvStatus{i:02d}"] for i in range(6)}
    ck([t for t, _ in st[0]] == [0.1, 1.1, 2.1], f"DrvStatus at 1 Hz: {[t for t, _ in st[0]]}")
    ck(sum(len(v) for v in st.values()) == 17 and len(st[5]) == 2,
       f"17 DrvStatus frames, 2 from the silent drive ({[len(st[i]) for i in range(6)]})")
    ck(st[2][1][1]["State"] == 3, "DrvStatus02: Tripped after the failure")
    ck([int(s_["RxErrors"]) for _, s_ in st[0]] == [0, 4, 4] and
       int(st[0][1][1]["DriveFaults"]) & 32, "DrvStatus00: RxErrors 0, 4, 4 and E2E at 1.1 s")


def case_can_realtime(plant, ck, argv):
    rc = in_netns(argv)
    if rc is not None:
        sys.exit(rc)
    thrust = [300.0, -200.0, 250.0, -150.0, 100.0, -80.0]
    name = f"r{os.getpid()}"
    bus = Bus(name)
    with tempfile.TemporaryDirectory() as d:
        out_csv, js = os.path.join(d, "t.csv"), os.path.join(d, "s.json")
        lc = lcm.LCM(URL)
        counter = [0] * N_ROV

        def on_meas(m):
            bus.recv_all()
            bus.send(*heartbeat(m.seq % 16))
            for i in range(N_ROV):
                bus.send(*thr_cmd(i, thrust[i], counter[i]))
                counter[i] = (counter[i] + 1) % 16
            lc.publish("HF_CMD", command_msg(m.seq, [0.0] * N_ROV))
        p = start([plant, "--scenario", ROV, "--lcm-url", URL, "--can", f"unix:{name}",
                   "--can-watchdog", "5", "--duration", "2", "--csv", out_csv,
                   "--summary-json", js, "--quiet"])
        serve(lc, p, on_meas)
        finish(p)
        ck(p.returncode == 0, "real time over CAN: exit 0")
        header, rows = read_csv(out_csv)
        with open(js) as f:
            s = json.load(f)
    drv = s["can"]["drives"]
    ck(all(d["refused"] == 0 for d in drv), "no frame refused")
    ck(all(d["accepted"] >= 10 for d in drv), f"frames applied as they come: "
       f"{[d['accepted'] for d in drv]} accepted")
    col = {n_: i for i, n_ in enumerate(header)}
    ck(abs(rows[-1][col["thr0_thrust_N"]] - 300.0) < 3.0,
       f"thruster 0 follows the CAN command: {rows[-1][col['thr0_thrust_N']]:.1f} N")


def main(argv):
    if len(argv) != 3:
        print(__doc__)
        return 2
    plant, case = argv[1], argv[2]
    ck = Check()
    if case == "cli":
        case_cli(plant, ck)
    elif case in ("drop_meas", "cmd_timeout", "cmd_timeout_realtime", "can_lockstep",
                  "can_realtime"):
        globals()["case_" + case](plant, ck, argv)
    else:
        print(f"unknown case {case}")
        return 2
    print(f"{case}: {ck.fails} failures")
    return 1 if ck.fails else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
