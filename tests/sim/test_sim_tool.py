#!/usr/bin/env python3
"""Tests of tools/sim itself (not of the controller), one CTest test per case:

  checks      the command checks of tools/hfsim/run.py flag what they must, on synthetic logs:
              a NaN thrust, a thrust beyond the rating, an angle outside the rudder range, a
              shaft-speed step beyond the rate limit, and a failed thruster still commanded
  recorder    the lossless LCM recorder's datagram decoder (short and fragmented messages)
  elf         the aarch64 ELF detection (header bytes) that decides on qemu-aarch64-static
  qemu        an aarch64 controller runs under qemu-aarch64-static -L / (an aarch64 stand-in)
  cli         bad command lines are refused (exit 2), a missing scenario is named (exit 1)
  pipeline    two scenarios in parallel (--jobs 2), each in its own network namespace, with
              tests/sim/stub_controller.py as the controller: every output is written, the
              summary's counters agree with lcm.log and truth.csv, the lockstep was on time,
              the mid-run loss is found in the log, the statistics window is the one asked for

usage: test_sim_tool.py CASE HF_PLANT_BUILD_DIR
"""
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from hfsim import run as hrun  # noqa: E402


class Check:
    def __init__(self):
        self.fails = 0

    def __call__(self, cond, what):
        print(("ok   " if cond else "FAIL ") + what)
        self.fails += 0 if cond else 1
        return cond


class FakeArgs:
    duration = 1000.0
    warmup = 0.0
    window = None
    controller = None
    controller_args = None
    build = os.path.join(ROOT, "build/host")
    realtime = False
    no_report = True

    @staticmethod
    def out_for(name):
        return os.path.join(tempfile.gettempdir(), name)


def synthetic_log(plan, n_cmd=20):
    """A log in the shape of logs.load_log: gentle commands within every limit."""
    n = len(plan.thrusters)
    k = np.array([t["k_N_s2"] for t in plan.thrusters])
    rate = np.array([t["speed_rate_rpm_s"] for t in plan.thrusters]) * plan.meas_period_s
    # shaft speed ramps at half the rate limit: rpm_j = 0.5 rate j, thrust = k (rpm/60)^2
    j = np.arange(n_cmd)[:, None]
    rpm = 0.5 * rate[None, :] * j
    thrust = k * (rpm / 60.0) ** 2
    cmd = {"seq": np.arange(n_cmd, dtype=float), "t_us": np.arange(n_cmd) * plan.meas_period_s * 1e6,
           "thrust": thrust, "rpm": np.full((n_cmd, n), np.nan), "angle": np.zeros((n_cmd, n)),
           "enabled": np.full(n_cmd, (1 << n) - 1, dtype=float), "n": np.full(n_cmd, n),
           "order": 2 * np.arange(n_cmd)}
    # log order as in a run: measurement k, command k, then the feedback after step k
    fb = {"faults": np.zeros((n_cmd, n)), "thrust": thrust.copy(), "order": 2 * np.arange(n_cmd) + 1}
    st = {"seq": cmd["seq"].copy(), "avail": np.full(n_cmd, (1 << n) - 1, dtype=float)}
    return {"counts": {}, "cmd": cmd, "fb": fb, "status": st}


def case_checks(ck, _build):
    sc = os.path.join(ROOT, "config/scenarios/tanker_env1_no2_loss.toml")
    plan = hrun.Plan(sc, FakeArgs())
    clean = synthetic_log(plan)
    # the plan's loss is at 1800 s; move it into the synthetic record: applied before
    # measurement 5 (2.5 s), so the feedback after step 5 is the first to show it
    plan.doc["failure"][0]["at_s"] = 2.5
    r = hrun.command_checks(plan, clean)
    ck(r["nonfinite_commands"] == 0 and r["out_of_rating_commands"] == 0 and
       r["rpm_steps_beyond_rate_limit"] == 0, f"clean synthetic log passes: {r['rpm_steps_beyond_rate_limit']}")
    ck(all(abs(x - 0.5) < 1e-9 for x in r["max_rpm_step_over_rate_limit"]),
       "speed steps at half the rate limit measured as 0.5")
    ck(r["mid_run_losses"] and r["mid_run_losses"][0].get("error"),
       "a loss that never shows in the feedback is reported as such")

    lg = synthetic_log(plan)
    lg["cmd"]["thrust"][3, 0] = math.nan
    ck(hrun.command_checks(plan, lg)["nonfinite_commands"] == 1, "NaN thrust (rpm NaN) found")
    lg = synthetic_log(plan)
    lg["cmd"]["angle"][4, 5] = math.nan
    ck(hrun.command_checks(plan, lg)["nonfinite_commands"] == 1, "NaN rudder angle found")
    lg = synthetic_log(plan)
    lg["cmd"]["thrust"][5, 2] = 350e3 * 1.001
    ck(hrun.command_checks(plan, lg)["out_of_rating_commands"] == 1, "No.3 above 350 kN found")
    lg = synthetic_log(plan)
    lg["cmd"]["thrust"][6, 2] = -1.0
    ck(hrun.command_checks(plan, lg)["out_of_rating_commands"] == 1,
       "No.3 reversed (not reversible: max_thrust_rev_N 0) found")
    lg = synthetic_log(plan)
    lg["cmd"]["angle"][7, 5] = math.radians(36.0)
    ck(hrun.command_checks(plan, lg)["out_of_rating_commands"] == 1, "rudder at 36 deg (> 35) found")
    lg = synthetic_log(plan)
    lg["cmd"]["thrust"][9, 5] = lg["cmd"]["thrust"][9, 5] + 400e3
    r = hrun.command_checks(plan, lg)
    ck(r["rpm_steps_beyond_rate_limit"] >= 1 and r["max_rpm_step_over_rate_limit"][5] > 1.0,
       f"a 400 kN step on No.6 is beyond its 6 rpm/s: {r['max_rpm_step_over_rate_limit'][5]:.1f} x")
    # the loss of No.2 (index 1): the feedback after step 5 shows it, command 6 can react
    lg = synthetic_log(plan)
    lg["fb"]["faults"][5:, 1] = 1
    good = hrun.command_checks(plan, lg)["mid_run_losses"][0]
    ck(good.get("first_cmd_seq") == 6 and good["reaction_ticks"] == 1 and
       not good["failed_thrusters_zero_in_first_cmd"],
       f"No.2 still commanded after its loss is caught: {good}")
    lg["cmd"]["thrust"][6:, 1] = 0.0
    good = hrun.command_checks(plan, lg)["mid_run_losses"][0]
    ck(good["failed_thrusters_zero_in_first_cmd"] and good["reaction_ticks"] == 1 and
       good["status_excludes_failed"] is False,
       f"zero after the loss seen; status mask still has it: {good}")


def case_recorder(ck, _build):
    """The recorder's LCM datagram decoder on hand-made datagrams (LCM 1.x udpm format)."""
    import struct
    from hfsim import recorder
    dec = recorder.Decoder()
    short = struct.pack(">II", recorder.MAGIC_SHORT, 7) + b"HF_CMD\0" + b"\x01\x02\x03"
    ck(dec.feed(short, ("a", 1)) == ("HF_CMD", b"\x01\x02\x03"), "short message: channel, payload")
    payload = bytes(range(256)) * 12  # 3072 bytes in three fragments
    chan = b"HF_TRUTH\0"
    parts = [payload[:1000], payload[1000:2100], payload[2100:]]
    offs = [0, 1000, 2100]
    dg = []
    for no, (part, off) in enumerate(zip(parts, offs)):
        head = struct.pack(">IIIIHH", recorder.MAGIC_LONG, 9, len(payload), off, no, 3)
        dg.append(head + (chan if no == 0 else b"") + part)
    # out of order: the last fragment first is dropped (no fragment 0 yet), so send 0, 2, 1
    got = [dec.feed(dg[0], ("a", 1)), dec.feed(dg[2], ("a", 1)), dec.feed(dg[1], ("a", 1))]
    ck(got[:2] == [None, None] and got[2] == ("HF_TRUTH", payload),
       "three fragments (0, 2, 1) reassembled into the 3072-byte message")
    ck(not dec.frags and dec.bad == 0, "nothing left pending, nothing counted bad")
    ck(dec.feed(b"XXXX1234abc\0", ("a", 1)) is None and dec.bad == 1, "foreign datagram refused")
    ck(dec.feed(b"LC0", ("a", 1)) is None and dec.bad == 2, "truncated datagram refused")
    try:
        recorder.parse_url("memq://")
        ck(False, "a non-udpm URL is refused")
    except ValueError:
        ck(True, "a non-udpm URL is refused")
    ck(recorder.parse_url("udpm://239.255.76.67:7667?ttl=0") == ("239.255.76.67", 7667), "URL parsed")


def case_elf(ck, build):
    with tempfile.TemporaryDirectory() as d:
        def hdr(machine, data=1, magic=b"\x7fELF"):
            p = os.path.join(d, f"f{machine}{data}")
            with open(p, "wb") as f:
                f.write(magic + bytes([2, data, 1]) + bytes(9) + (2).to_bytes(2, "little") +
                        machine.to_bytes(2, "little" if data == 1 else "big") + bytes(40))
            return p
        ck(hrun.is_aarch64_elf(hdr(183)), "e_machine 183 little-endian: aarch64")
        ck(hrun.is_aarch64_elf(hdr(183, data=2)), "e_machine 183 big-endian header: aarch64")
        ck(not hrun.is_aarch64_elf(hdr(62)), "x86-64 (62): not aarch64")
        ck(not hrun.is_aarch64_elf(hdr(183, magic=b"\x7fELG")), "no ELF magic: not aarch64")
        short = os.path.join(d, "short")
        open(short, "wb").write(b"\x7fELF")
        ck(not hrun.is_aarch64_elf(short), "truncated header: not aarch64")
    ck(not hrun.is_aarch64_elf(os.path.join(build, "plant_sim/app/hf-plant")),
       "the native hf-plant is not aarch64")
    ck(not hrun.is_aarch64_elf(os.path.join(ROOT, "missing-file")), "missing file: not aarch64")


def sim(args, **kw):
    p = subprocess.run([os.path.join(ROOT, "tools/sim")] + args, capture_output=True, text=True,
                       timeout=900, **kw)
    print(f"$ tools/sim {' '.join(args)}\n  exit {p.returncode}")
    for line in (p.stdout + p.stderr).splitlines()[-30:]:
        print("  | " + line)
    return p


def case_qemu(ck, build):
    """--controller with an aarch64 ELF runs it under qemu-aarch64-static -L / (the plant stays
    native). The controller here is tests/sim/data/fake_aarch64_controller.c, compiled for
    aarch64 now: it opens the LCM port, prints its arguments and answers nothing, so the plant
    stops after 10 reply timeouts (exit 3) and tools/sim reports the run as not finished."""
    import shutil as sh
    gcc = sh.which("aarch64-linux-gnu-gcc")
    if not (gcc and sh.which("qemu-aarch64-static")):
        print("SKIP: no aarch64-linux-gnu-gcc or qemu-aarch64-static")
        sys.exit(77)
    d = os.path.join(build, "tests/sim/out/qemu")
    sh.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    exe = os.path.join(d, "fake-controller-aarch64")
    p = subprocess.run([gcc, "-O1", "-o", exe, os.path.join(HERE, "data/fake_aarch64_controller.c")],
                       capture_output=True, text=True)
    if not ck(p.returncode == 0, f"aarch64 stand-in compiled {p.stderr[-300:]}"):
        return
    ck(hrun.is_aarch64_elf(exe), "it is an aarch64 ELF")
    sc = os.path.join(ROOT, "config/scenarios/rov_track03_all.toml")
    out = os.path.join(d, "run")
    p = sim([sc, "--build", build, "--controller", exe, "--out", out, "--duration", "5",
             "--reply-timeout", "0.05", "--no-report", "--quiet"])
    ck(p.returncode == 1, "the run did not finish (nobody answered): exit 1")
    with open(os.path.join(out, "procs.json")) as f:
        procs = json.load(f)
    cmd = procs["controller_cmd"]
    ck(cmd[:3] == ["qemu-aarch64-static", "-L", "/"] and cmd[3] == exe,
       f"controller started as qemu-aarch64-static -L / EXE: {cmd[:4]}")
    ck(procs["plant_cmd"][0].endswith("hf-plant") and not hrun.is_aarch64_elf(procs["plant_cmd"][0]),
       "the plant ran natively")
    with open(os.path.join(out, "controller.out")) as f:
        text = f.read()
    ck("fake aarch64 controller: --vessel" in text and "--lockstep" in text,
       "the emulated controller ran with --vessel ... --lockstep")
    ck("stopped by SIGTERM" in text and procs["controller_rc"] == 0, "and stopped on SIGTERM, exit 0")
    with open(os.path.join(out, "summary.json")) as f:
        s = json.load(f)
    ck(s["controller_emulated"] is True and s["plant"]["exit_code"] == 3 and
       s["plant"]["stopped_no_controller"], "summary: emulated, plant stopped (exit 3)")


def case_cli(ck, build):
    sc = os.path.join(ROOT, "config/scenarios/rov_track03_all.toml")
    for bad in (["--duration", "-1"], ["--duration", "nan"], ["--jobs", "0"], ["--warmup", "-5"],
                ["--reply-timeout", "0"], ["--bogus"]):
        p = sim([sc, "--build", build] + bad)
        ck(p.returncode == 2, f"{' '.join(bad)}: exit 2")
    p = sim([os.path.join(ROOT, "config/scenarios/missing.toml"), "--build", build])
    ck(p.returncode == 1 and "missing.toml" in p.stderr, "missing scenario: exit 1, named")
    p = sim([sc, "--build", build, "--controller", os.path.join(ROOT, "no-such-controller")])
    ck(p.returncode == 1 and "no-such-controller" in p.stderr, "missing controller: exit 1, named")


def case_pipeline(ck, build):
    stub = os.path.join(HERE, "stub_controller.py")
    tk = os.path.join(ROOT, "config/scenarios/tanker_env1_no2_loss.toml")
    rov = os.path.join(ROOT, "config/scenarios/rov_track03_t3_mid.toml")
    # kept in the build tree for a look after a failure; emptied first
    d = os.path.join(build, "tests/sim/out/pipeline")
    shutil.rmtree(d, ignore_errors=True)
    if True:
        p = sim([tk, rov, "--jobs", "2", "--build", build, "--controller", stub, "--out", d,
                 "--duration", "1900", "--warmup", "100", "--window", "1700", "--quiet"])
        ck(p.returncode == 0, "two scenarios in parallel: exit 0")
        ck("| tanker_env1_no2_loss |" in p.stdout and "| rov_track03_t3_mid |" in p.stdout,
           "the statistics table has both runs")
        for name, mode in (("tanker_env1_no2_loss", "dp"), ("rov_track03_t3_mid", "track")):
            out = os.path.join(d, name)
            want = ["truth.csv", "lcm.log", "summary.json", "report.md", "tau.png", "thrusters.png"]
            want += ["footprint.png", "bls_distance.png", "motions.png"] if mode == "dp" else \
                ["track.png", "track_errors.png"]
            missing = [f for f in want if not os.path.isfile(os.path.join(out, f))]
            ck(not missing, f"{name}: every output written (missing {missing})")
            with open(os.path.join(out, "summary.json")) as f:
                s = json.load(f)
            ck(s["schema"] == "holdfast.run/1" and s["scenario"] == name and s["mode"] == mode,
               f"{name}: schema, scenario, mode")
            ck(s["git_commit"] and len(s["git_commit"]) == 40, f"{name}: git commit recorded")
            ck(abs(s["sim_s"] - 1900.0) < 1e-6, f"{name}: simulated 1900 s: {s['sim_s']}")
            pl = s["plant"]
            period = 0.5 if mode == "dp" else 0.1
            nmeas = int(round(1900 / period)) + 1
            ck(pl["measurements"] == nmeas, f"{name}: {nmeas} measurements: {pl['measurements']}")
            ck(s["lockstep_on_time"] and pl["missed"] == 0 and pl["late"] == 0,
               f"{name}: every reply on time")
            with open(os.path.join(out, "truth.csv")) as f:
                rows = sum(1 for _ in f) - 1
            ck(rows == nmeas, f"{name}: truth.csv has one row per measurement ({rows})")
            lm = s["lcm_messages"]
            # the recorder (tools/hfsim/recorder.py) loses nothing, even on a loaded machine
            ck(lm.get("HF_CMD", 0) >= pl["commands_received"] and lm.get("HF_MEAS", 0) == nmeas
               and s["udp_stats"].get("RcvbufErrors") == 0,
               f"{name}: lcm.log has the commands and measurements: {lm}")
            ck(s["checks"]["commands"] == lm.get("HF_CMD"), f"{name}: checks read every command")
            ck(s["controller_exit_code"] == 0 and s["controller_summary"].get("ticks", 0) >= nmeas - 1,
               f"{name}: the controller stopped cleanly on SIGTERM and printed its summary")
            loss = s["checks"]["mid_run_losses"]
            at = 1800.0 if mode == "dp" else 400.0
            ck(len(loss) == 1 and loss[0]["at_s"] == at and loss[0].get("reaction_ticks") == 1
               and loss[0].get("failed_thrusters_zero_in_first_cmd") is True,
               f"{name}: the loss at {at} s found, the stub reacts on the next tick: {loss}")
            st = s["statistics"]
            if mode == "dp":
                ck(st["samples"] == int(round(1700 / 0.5)) and abs(st["t_first_s"] - 100.0) < 1e-9,
                   f"{name}: window 100-1800 s = 3400 samples: {st['samples']}")
                ck(0 < st["bls_radius_m"] <= st["bls_max_distance_m"] + 1e-9,
                   f"{name}: 0 < BLS radius {st['bls_radius_m']:.2f} <= max distance "
                   f"{st['bls_max_distance_m']:.2f}")
            else:
                ck(st["legs_total"] == 5 and len(st["legs"]) >= 1, f"{name}: 5 legs")
            with open(os.path.join(out, "report.md")) as f:
                rep = f.read()
            ck(f"# Run report: {name}" in rep and "## Statistics" in rep and ".png)" in rep,
               f"{name}: report.md has the statistics and the plots")


def main(argv):
    if len(argv) != 3:
        print(__doc__)
        return 2
    case, build = argv[1], os.path.abspath(argv[2])
    ck = Check()
    cases = {"checks": case_checks, "elf": case_elf, "cli": case_cli, "pipeline": case_pipeline,
             "recorder": case_recorder, "qemu": case_qemu}
    if case not in cases:
        print(f"unknown case {case}")
        return 2
    cases[case](ck, build)
    print(f"{case}: {ck.fails} failures")
    return 1 if ck.fails else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
