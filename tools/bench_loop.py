#!/usr/bin/env python3
"""Closed-loop benchmarks: hf-plant + hf-controller over LCM UDP, each beside its baseline.

Called by tools/bench (section "closed loop"); docs/benchmarks-loop.md describes the cases.
Everything runs inside ONE private network namespace (`unshare -n`: loopback only, 239.0.0.0/8
routed to lo, TTL 0): the script re-executes itself there and refuses to run if the namespace
has any interface but lo.

  1. lockstep wall time: the scenario (default 3 h tanker Env-I, 21600 steps) with
     hf-plant --lockstep against hf-controller --lockstep, beside hf-plant --lockstep
     --open-loop (the plant alone, no controller, nothing waited for), beside hf-plant
     --lockstep against `loop_lcm echo` (a trivial controller: the plant and LCM, no control
     computation), and beside the same number of raw UDP ping-pongs (`loop_udp`: the floor).
  2. round trip, HF_MEAS published -> HF_CMD with its seq received: `loop_lcm client` (plays
     the plant) against hf-controller --lockstep and against `loop_lcm echo`, beside
     `loop_udp client` against `loop_udp echo` (the same client shape and datagram sizes):
     median and p99.
  3. real time at the scenario's measurement rate: hf-controller --rate-hz (with hf-plant in
     real time feeding it) release latency p50/p99/max from its summary, beside cyclictest
     run at the same time with the same policy (SCHED_FIFO 40, same period, mlockall, pinned to
     the same CPU), idle and with a busy loop pinned to the other CPU.

Repeats (--repeat, default 3) go round all runs of 1 and 2; each figure is the lowest over the
repeats (load only ever adds time). Writes <out>/loop.md, loop.json and the programs' output
under <out>/loop-logs/. Exit 0 when every run worked (the 5 s target is reported, not an error,
unless --strict), 1 otherwise, 2 on usage errors.
"""
import argparse
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
NETNS_SETUP = [["ip", "link", "set", "lo", "up"], ["ip", "link", "set", "lo", "multicast", "on"],
               ["ip", "route", "add", "239.0.0.0/8", "dev", "lo"]]
LCM_URL = "udpm://239.255.76.67:7667?ttl=0"
RT_PRIORITY = 40  # hf-controller's SCHED_FIFO priority (firmware/app/hf_controller_main.c)
CFLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-Wconversion",
          "-Wsign-conversion", "-Wdouble-promotion", "-Wshadow", "-Wundef", "-Wcast-align",
          "-Wmissing-prototypes", "-Wstrict-prototypes", "-Wfloat-conversion", "-Wvla"]


def log(msg):
    print(f"  [loop] {msg}", file=sys.stderr, flush=True)


# ---- building the two probe programs ---------------------------------------------------------

def build_probes(build, lcm_prefix):
    """Compile tests/bench/loop/loop_udp.c and loop_lcm.c into <build>/bench_loop/ (the
    generated C types and libhf_lcm_c.a of the same build tree, liblcm of the venv)."""
    out = os.path.join(build, "bench_loop")
    os.makedirs(out, exist_ok=True)
    src = os.path.join(ROOT, "tests", "bench", "loop")
    cc = os.environ.get("CC", "cc")
    cmds = [[cc] + CFLAGS + ["-o", os.path.join(out, "loop_udp"), os.path.join(src, "loop_udp.c")],
            [cc] + CFLAGS + ["-isystem", os.path.join(build, "lcm_gen", "c"),
                             "-isystem", os.path.join(lcm_prefix, "include"),
                             "-I", os.path.join(ROOT, "lcm_types"),
                             "-o", os.path.join(out, "loop_lcm"), os.path.join(src, "loop_lcm.c"),
                             os.path.join(build, "lcm_types", "libhf_lcm_c.a"),
                             "-L", os.path.join(lcm_prefix, "lib"),
                             "-Wl,-rpath," + os.path.join(lcm_prefix, "lib"), "-llcm", "-lm"]]
    for c in cmds:
        p = subprocess.run(c, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if p.returncode != 0:
            raise RuntimeError("compile failed: " + " ".join(c) + "\n" + p.stdout)
    return os.path.join(out, "loop_udp"), os.path.join(out, "loop_lcm")


# ---- processes ------------------------------------------------------------------------------

class Procs:
    """Processes this script started; stopped by their own pid only."""

    def __init__(self, logdir):
        self.logdir = logdir
        self.live = []

    def start(self, name, cmd):
        out = open(os.path.join(self.logdir, name + ".out"), "w")
        err = open(os.path.join(self.logdir, name + ".err"), "w")
        p = subprocess.Popen(cmd, stdout=out, stderr=err, stdin=subprocess.DEVNULL)
        p.hf_name, p.hf_files = name, (out, err)
        self.live.append(p)
        return p

    def wait_line(self, p, pattern, timeout_s=15.0):
        """Wait until the process's stderr has a line matching pattern (it is subscribed)."""
        t_end = time.monotonic() + timeout_s
        fn = os.path.join(self.logdir, p.hf_name + ".err")
        while time.monotonic() < t_end:
            with open(fn) as fh:
                if re.search(pattern, fh.read(), re.M):
                    return
            if p.poll() is not None:
                raise RuntimeError(f"{p.hf_name} exited ({p.returncode}) before it was ready: "
                                   + self.text(p, "err")[-400:])
            time.sleep(0.02)
        raise RuntimeError(f"{p.hf_name}: not ready after {timeout_s:.0f} s")

    def finish(self, p, sig=None, timeout_s=600.0):
        if sig is not None and p.poll() is None:
            p.send_signal(sig)
        try:
            p.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
        for f in p.hf_files:
            f.close()
        if p in self.live:
            self.live.remove(p)
        return p.returncode

    def text(self, p, which="out"):
        with open(os.path.join(self.logdir, f"{p.hf_name}.{which}")) as fh:
            return fh.read()

    def stop_all(self):
        for p in list(self.live):
            self.finish(p, signal.SIGKILL, 5.0)


def kv(line):
    return {k: float(v) if re.fullmatch(r"[-+0-9.eE]+", v) else v
            for k, v in re.findall(r"(\w+)=(\S+)", line)}


def result_line(text, kind):
    m = re.search(rf"^result {kind} (.*)$", text, re.M)
    if not m:
        raise RuntimeError(f"no 'result {kind}' line in: {text[-300:]}")
    return kv(m.group(1))


def plant_summary(text):
    m = re.search(r"simulated\s+([0-9.]+) s in ([0-9.]+) s wall", text)
    c = re.search(r"commands\s+received (\d+), used (\d+), missed (\d+).*?late (\d+), "
                  r"unmatched (\d+), wrong size (\d+)", text)
    if not m:
        raise RuntimeError("hf-plant summary not found: " + text[-300:])
    r = {"sim_s": float(m.group(1)), "wall_s": float(m.group(2))}
    if c:
        r.update(zip(("received", "used", "missed", "late", "unmatched", "wrong_size"),
                     map(int, c.groups())))
    w = re.search(r"reply wait\s+max ([0-9.]+) ms", text)
    if w:
        r["reply_wait_max_ms"] = float(w.group(1))
    return r


def controller_summary(text):
    r = {}
    m = re.search(r"tick time\s+p50 (\d+) us, p99 (\d+) us, max (\d+) us", text)
    if m:
        r["tick_p50_us"], r["tick_p99_us"], r["tick_max_us"] = map(int, m.groups())
    m = re.search(r"jitter\s+p50 (\d+) us, p99 (\d+) us, max (\d+) us .*?(\d+) releases", text)
    if m:
        r["jitter_p50_us"], r["jitter_p99_us"], r["jitter_max_us"], r["releases"] = \
            map(int, m.groups())
    m = re.search(r"overruns\s+(\d+) \(releases skipped (\d+)\)", text)
    if m:
        r["overruns"], r["skipped"] = map(int, m.groups())
    m = re.search(r"measurements rejected (\d+); saturated ticks (\d+)", text)
    if m:
        r["meas_rejected"], r["saturated_ticks"] = map(int, m.groups())
    m = re.search(r"ticks\s+(\d+) \(core (\d+)\), final mode (\w+)", text)
    if m:
        r["ticks"], r["core_ticks"], r["final_mode"] = int(m.group(1)), int(m.group(2)), m.group(3)
    return r


# ---- the runs -------------------------------------------------------------------------------

class Bench:
    def __init__(self, a, probes):
        self.a = a
        self.udp, self.lcm = probes
        self.plant = os.path.join(a.build, "plant_sim", "app", "hf-plant")
        self.ctl = os.path.join(a.build, "firmware", "app", "hf-controller")
        sc = tomllib.load(open(a.scenario, "rb"))["scenario"]
        self.period_s = float(sc["meas_period_s"])
        self.sim_s = a.sim_s if a.sim_s else float(sc["duration_s"])
        self.steps = int(round(self.sim_s / self.period_s))
        self.vessel = os.path.normpath(os.path.join(os.path.dirname(a.scenario), sc["vessel"]))
        self.n_thr = len(tomllib.load(open(self.vessel, "rb"))["thruster"])
        self.logdir = os.path.join(a.out, "loop-logs")
        os.makedirs(self.logdir, exist_ok=True)
        self.procs = Procs(self.logdir)
        self.runs = {}  # name -> list of per-repeat dicts
        self.errors = []
        sizes = kv(subprocess.run([self.lcm, "sizes"], stdout=subprocess.PIPE, text=True,
                                  check=True).stdout)
        self.sizes = {k: int(v) for k, v in sizes.items()}

    def record(self, name, fn):
        try:
            r = fn()
        except Exception as e:  # noqa: BLE001 - report, go on with the other runs
            self.errors.append(f"{name}: {e}")
            log(f"{name}: ERROR {e}")
            self.procs.stop_all()
            return
        self.runs.setdefault(name, []).append(r)
        if "cyclictest" in r:
            c, y = r["controller"], r["cyclictest"]
            log(f"{name}: hf-controller p50/p99/max {c.get('jitter_p50_us')}/"
                f"{c.get('jitter_p99_us')}/{c.get('jitter_max_us')} us ({c.get('releases')} "
                "releases, overruns "
                f"{c.get('overruns')}); cyclictest {y['p50_us']}/{y['p99_us']}/{y['max_us']} us "
                f"({y['releases']})")
            return
        log(f"{name}: " + ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                                   for k, v in r.items() if k in (
                                       "wall_s", "p50_us", "p99_us", "max_us", "missed",
                                       "meas_rejected")))

    def start_controller(self, name, extra, cpu=None):
        cmd = [self.ctl, "--vessel", self.vessel, "--lcm-url", LCM_URL] + extra
        if cpu is not None:
            cmd = ["taskset", "-c", str(cpu)] + cmd
        p = self.procs.start(name, cmd)
        self.procs.wait_line(p, r"^hf-controller: vessel ")  # printed once LCM is subscribed
        return p

    def start_echo(self, name):
        p = self.procs.start(name, [self.lcm, "echo", "--thrusters", str(self.n_thr),
                                    "--url", LCM_URL])
        self.procs.wait_line(p, r"ready")
        return p

    def plant_lockstep(self, name, extra):
        p = self.procs.start(name, [self.plant, "--scenario", self.a.scenario, "--lockstep",
                                    "--duration", repr(self.sim_s), "--lcm-url", LCM_URL,
                                    "--quiet"] + extra)
        rc = self.procs.finish(p)
        if rc != 0:
            raise RuntimeError(f"hf-plant exit {rc}: {self.procs.text(p, 'err')[-300:]}")
        r = plant_summary(self.procs.text(p))
        if r.get("missed", 0) or r.get("late", 0) or r.get("unmatched", 0):
            raise RuntimeError(f"replies missed/late/unmatched: {r}")
        return r

    def run_closed(self, rep):
        c = self.start_controller(f"closed.{rep}.controller", ["--lockstep"])
        r = self.plant_lockstep(f"closed.{rep}.plant", [])
        self.procs.finish(c, signal.SIGTERM, 10)
        r.update(controller_summary(self.procs.text(c)))
        return r

    def run_echo_plant(self, rep):
        e = self.start_echo(f"echo_plant.{rep}.echo")
        r = self.plant_lockstep(f"echo_plant.{rep}.plant", [])
        self.procs.finish(e, signal.SIGTERM, 10)
        return r

    def run_open(self, rep):
        return self.plant_lockstep(f"open.{rep}.plant", ["--open-loop"])

    def lcm_client(self, name):
        p = self.procs.start(name, [self.lcm, "client", "--thrusters", str(self.n_thr),
                                    "--url", LCM_URL, "--period-s", repr(self.period_s),
                                    "--n", str(self.steps), "--warmup", "200"])
        rc = self.procs.finish(p)
        if rc != 0:
            raise RuntimeError(f"loop_lcm client exit {rc}: {self.procs.text(p, 'err')[-300:]}")
        return result_line(self.procs.text(p), "lcm")

    def run_rtt_controller(self, rep):
        c = self.start_controller(f"rtt_ctl.{rep}.controller", ["--lockstep"])
        r = self.lcm_client(f"rtt_ctl.{rep}.client")
        self.procs.finish(c, signal.SIGTERM, 10)
        r.update(controller_summary(self.procs.text(c)))
        if r.get("final_mode") != "DP":
            raise RuntimeError(f"controller not in DP at the end ({r.get('final_mode')})")
        return r

    def run_rtt_echo(self, rep):
        e = self.start_echo(f"rtt_echo.{rep}.echo")
        r = self.lcm_client(f"rtt_echo.{rep}.client")
        self.procs.finish(e, signal.SIGTERM, 10)
        return r

    def run_udp(self, rep):
        s = self.sizes
        common = ["--group", "239.255.76.70", "--port", "7701",
                  "--ping-bytes", f"{s['bytes_fb']},{s['bytes_meas']}",
                  "--pong-bytes", f"{s['bytes_cmd']},{s['bytes_status']}"]
        e = self.procs.start(f"udp.{rep}.echo", [self.udp, "echo"] + common)
        self.procs.wait_line(e, r"ready")
        p = self.procs.start(f"udp.{rep}.client", [self.udp, "client", "--n", str(self.steps),
                                                   "--warmup", "200"] + common)
        rc = self.procs.finish(p)
        self.procs.finish(e, None, 10)  # the client's stop datagram ends it
        if rc != 0:
            raise RuntimeError(f"loop_udp client exit {rc}: {self.procs.text(p, 'err')[-300:]}")
        return result_line(self.procs.text(p), "udp")

    def run_rt(self, load):
        """Controller (+ real-time plant) and cyclictest at the same time on the same CPU."""
        a, hz = self.a, self.a.rt_hz or 1.0 / self.period_s
        ncpu = os.cpu_count() or 1
        rt_cpu = a.rt_cpu if a.rt_cpu is not None else ncpu - 1
        load_cpu = 0 if rt_cpu != 0 else 1
        pin = ncpu > 1
        if load and not pin:
            raise RuntimeError("one CPU: no other core to load")
        n = int(round(a.rt_s * hz))
        period_us = int(round(1e6 / hz))
        busy = None
        try:
            if load:
                busy = self.procs.start(f"rt_{load}.busy", ["taskset", "-c", str(load_cpu), "sh",
                                                             "-c", "while :; do :; done"])
            c = self.start_controller(f"rt_{load or 'idle'}.controller",
                                      ["--rate-hz", repr(hz), "--duration", repr(a.rt_s)],
                                      rt_cpu if pin else None)
            pl = self.procs.start(f"rt_{load or 'idle'}.plant",
                                  [self.plant, "--scenario", a.scenario, "--duration",
                                   repr(a.rt_s + 10.0), "--lcm-url", LCM_URL, "--quiet"])
            cyc_cmd = ["cyclictest", "-m", "-p", str(RT_PRIORITY), "--policy=fifo",
                       "-i", str(period_us), "-d", "0", "-l", str(n), "-t", "1", "-q", "-v",
                       "--laptop"] + (["-a", str(rt_cpu)] if pin else [])
            cy = self.procs.start(f"rt_{load or 'idle'}.cyclictest", cyc_cmd)
            rc_c = self.procs.finish(c, None, a.rt_s + 30)
            rc_y = self.procs.finish(cy, None, a.rt_s + 30)
            self.procs.finish(pl, signal.SIGTERM, 10)
        finally:
            if busy is not None:
                self.procs.finish(busy, signal.SIGKILL, 5)
        if rc_c != 0 or rc_y != 0:
            raise RuntimeError(f"controller exit {rc_c}, cyclictest exit {rc_y}: "
                               + self.procs.text(cy, "err")[-300:])
        err = self.procs.text(c, "err")
        if "running anyway" in err or "not permitted" in err or "not locked" in err:
            raise RuntimeError("hf-controller could not get SCHED_FIFO / mlockall: "
                               + err[-300:])
        r = {"controller": controller_summary(self.procs.text(c)), "hz": hz,
             "cpu": rt_cpu if pin else None, "load_cpu": load_cpu if load else None}
        lat = [int(m.group(1)) for m in
               re.finditer(r"^\s*0:\s*\d+:\s*(\d+)\s*$", self.procs.text(cy), re.M)]
        if not lat:
            raise RuntimeError("no cyclictest samples")
        r["cyclictest"] = hist_quantiles(lat)
        return r


def hist_upper_us(v):
    """Upper edge of the hf_rt histogram bin holding v us (firmware/port/hf_rt.c): 1 us bins
    below 1 ms, 100 us bins to 100 ms, then the overflow bin (None: the maximum is reported)."""
    if v < 1000:
        return v + 1
    if v < 100000:
        return 1000 + ((v - 1000) // 100 + 1) * 100
    return None


def hist_quantiles(lat_us):
    """p50/p99/max of integer-us samples by the rule of hf_rt_hist_quantile_us: the upper edge
    of the bin holding the ceil(p n)-th smallest sample, capped at the maximum."""
    s = sorted(lat_us)
    n = len(s)

    def q(p):
        up = hist_upper_us(s[max(1, math.ceil(p * n)) - 1])
        return s[-1] if up is None else min(up, s[-1])
    return {"p50_us": q(0.5), "p99_us": q(0.99), "max_us": s[-1], "releases": n}


# ---- the report -----------------------------------------------------------------------------

def lowest(runs, key):
    vals = [r[key] for r in runs or [] if key in r]
    return min(vals) if vals else None


def fmt(x, unit=""):
    if x is None:
        return "-"
    s = f"{x:,.0f}" if abs(x) >= 100 else f"{x:.3g}"
    return s + (" " + unit if unit else "")


def fmt_ratio(r):
    if r is None:
        return "-"
    return f"{r:.3g} (1/{1 / r:.3g})" if 0 < r < 1 else f"{r:.3g}"


def make_rows(b):
    R, rows = b.runs, []

    def row(case, val, unit, base, bval, target="-", ok=None):
        ratio = val / bval if val is not None and bval else None
        res = "-" if ok is None else ("PASS" if ok else "MISS")
        rows.append({"case": case, "value": val, "unit": unit, "baseline": base,
                     "baseline_value": bval, "ratio": ratio, "target": target, "result": res})

    h = b.sim_s / 3600.0
    tag = f"{b.scenario_name}_{h:g}h" if h == round(h) else f"{b.scenario_name}_{b.sim_s:g}s"
    # The target is for 3 h (21600 steps of 0.5 s); a shorter run is judged pro rata.
    tgt = b.a.target_s * b.sim_s / 10800.0
    w = lowest(R.get("closed"), "wall_s")
    row(f"loop.lockstep.{tag}.wall_s", w, "s", "loop.plant.open_loop.wall_s",
        lowest(R.get("open"), "wall_s"),
        f"< {tgt:.3g} s" + ("" if b.sim_s == 10800.0 else f" ({b.a.target_s:g} s per 3 h)"),
        None if w is None else w < tgt)
    row(f"loop.lockstep.{tag}.wall_s", w, "s", "loop.plant.lcm_echo.wall_s",
        lowest(R.get("echo_plant"), "wall_s"))
    row(f"loop.lockstep.{tag}.wall_s", w, "s", f"loop.udp.pingpong_{b.steps}.wall_s",
        lowest(R.get("udp"), "wall_s"))
    for q in ("p50", "p99"):
        c, e, u = (lowest(R.get(k), q + "_us") for k in ("rtt_ctl", "rtt_echo", "udp"))
        row(f"loop.rtt.lcm_controller.{q}_us", c, "us", f"loop.rtt.udp.{q}_us", u)
        row(f"loop.rtt.lcm_controller.{q}_us", c, "us", f"loop.rtt.lcm_echo.{q}_us", e)
        row(f"loop.rtt.lcm_echo.{q}_us", e, "us", f"loop.rtt.udp.{q}_us", u)
    for load in ("idle", "loaded"):
        r = (R.get("rt_" + load) or [None])[0]
        for q in ("p50", "p99", "max"):
            c = r["controller"].get(f"jitter_{q}_us") if r else None
            y = r["cyclictest"].get(q + "_us") if r else None
            row(f"loop.rt.{load}.hf_controller.jitter_{q}_us", c, "us",
                f"loop.rt.{load}.cyclictest.{q}_us", y)
    return rows


def write_report(b, rows, t0):
    a, R = b.a, b.runs
    hdr = ["case", "value", "baseline", "baseline value", "ratio", "target", "result"]
    table = [hdr] + [[r["case"], fmt(r["value"], r["unit"]), r["baseline"],
                      fmt(r["baseline_value"], r["unit"]), fmt_ratio(r["ratio"]), r["target"],
                      r["result"]] for r in rows]
    widths = [max(len(t[i]) for t in table) for i in range(len(hdr))]
    lines = ["| " + " | ".join(t[i].ljust(widths[i]) for i in range(len(hdr))) + " |"
             for t in table]
    lines.insert(1, "|" + "|".join("-" * (w + 2) for w in widths) + "|")

    def per_step(key, other):
        x, y = lowest(R.get(key), "wall_s"), lowest(R.get(other), "wall_s")
        return "-" if x is None or y is None else f"{(x - y) / b.steps * 1e6:.1f} us"

    cl = (R.get("closed") or [{}])
    rc = (R.get("rtt_ctl") or [{}])
    hz = a.rt_hz or 1.0 / b.period_s
    rt = {k: (R.get("rt_" + k) or [None])[0] for k in ("idle", "loaded")}
    notes = [
        f"- Scenario `{os.path.relpath(a.scenario, ROOT)}`, {b.sim_s:g} s simulated = {b.steps} "
        f"steps of {b.period_s:g} s; vessel `{os.path.relpath(b.vessel, ROOT)}` ({b.n_thr} "
        f"thrusters). Release build `{os.path.relpath(a.build, ROOT)}`. {a.repeat} repeat(s) of "
        "items 1-2, the lowest of each figure kept.",
        "- `loop.lockstep.*.wall_s`: hf-plant's own loop wall time (its summary: \"simulated .. s "
        "in .. s wall\") with `--lockstep` against `hf-controller --lockstep`; no CSV, no logger. "
        f"Replies missed/late/unmatched: {[r.get('missed') for r in cl]}/"
        f"{[r.get('late') for r in cl]}/{[r.get('unmatched') for r in cl]}; controller tick time "
        f"p50/p99/max {cl[0].get('tick_p50_us')}/{cl[0].get('tick_p99_us')}/"
        f"{cl[0].get('tick_max_us')} us; plant reply wait max "
        f"{fmt(lowest(cl, 'reply_wait_max_ms'), 'ms')}.",
        "- `loop.plant.open_loop.wall_s`: `hf-plant --lockstep --open-loop` (the plant alone: "
        "same model, same LCM publications, no command waited for). "
        "`loop.plant.lcm_echo.wall_s`: `hf-plant --lockstep` against `loop_lcm echo`, a "
        "trivial controller answering each HF_MEAS with a zero HF_CMD and HF_STATUS "
        f"(plant + LCM round trips, no control). Per step: controller "
        f"{per_step('closed', 'echo_plant')} (closed - echo), LCM round trip "
        f"{per_step('echo_plant', 'open')} (echo - open loop).",
        f"- `loop.udp.pingpong_{b.steps}.wall_s` and `loop.rtt.udp.*`: `loop_udp`, {b.steps} "
        "raw UDP rounds over the same loopback multicast with TTL 0: per round the client "
        f"sends {b.sizes['bytes_fb']} + {b.sizes['bytes_meas']} bytes (HF_THR_FB, HF_MEAS as "
        f"LCM sends them), the echo answers {b.sizes['bytes_cmd']} + "
        f"{b.sizes['bytes_status']} bytes (HF_CMD, HF_STATUS); wall = sum of the timed rounds "
        "(the floor).",
        f"- `loop.rtt.*`: {b.steps} rounds (after 200 untimed) from just before HF_MEAS is "
        "published to the arrival of the HF_CMD with its seq (hf-plant times its reply wait "
        "the same way). `lcm_controller`: `loop_lcm client` (plays hf-plant: HF_THR_FB, HF_MEAS, "
        "HF_SETPOINT until answered; DP, body origin a few metres off the set point) against "
        f"`hf-controller --lockstep` (final mode {rc[0].get('final_mode')}, tick p50/p99 "
        f"{rc[0].get('tick_p50_us')}/{rc[0].get('tick_p99_us')} us, measurements rejected by "
        f"the estimator {rc[0].get('meas_rejected')}, saturated ticks "
        f"{rc[0].get('saturated_ticks')}); `lcm_echo`: the same "
        "client against `loop_lcm echo`; max: controller "
        f"{fmt(lowest(R.get('rtt_ctl'), 'max_us'), 'us')}, echo "
        f"{fmt(lowest(R.get('rtt_echo'), 'max_us'), 'us')}, UDP "
        f"{fmt(lowest(R.get('udp'), 'max_us'), 'us')}.",
        f"- `loop.rt.*`: {a.rt_s:g} s at {hz:g} Hz (the scenario's measurement rate unless "
        "HF_BENCH_RT_HZ / --rt-hz): `hf-controller --rate-hz` (SCHED_FIFO 40, mlockall, its own "
        "set-up) with `hf-plant` in real time feeding it, and at the same time `cyclictest -m "
        f"-p {RT_PRIORITY} --policy=fifo -i <period> -d 0 -t 1 --laptop` (no PM QoS request, as "
        "hf-controller makes none), both pinned to the same CPU; `loaded`: plus a busy loop "
        "(`sh -c 'while :; do :; done'`) pinned to the other CPU. Release latency = wake-up "
        "minus scheduled release; p50/p99 as hf_rt's histogram (upper edge of the 1 us bin of the "
        "ceil(p n)-th sample), the same rule applied to cyclictest's samples.",
    ]
    for k, r in rt.items():
        if r:
            c = r["controller"]
            notes.append(f"  - {k}: CPU {r['cpu']}" + (f", load on CPU {r['load_cpu']}"
                                                      if r["load_cpu"] is not None else "")
                         + f"; hf-controller {c.get('releases')} releases, overruns "
                         f"{c.get('overruns')} (skipped {c.get('skipped')}), tick p99 "
                         f"{c.get('tick_p99_us')} us, final mode {c.get('final_mode')}; "
                         f"cyclictest {r['cyclictest']['releases']} samples.")
    load = os.getloadavg()
    summary = (f"{len(rows)} rows; {time.time() - t0:.0f} s on {os.uname().nodename} "
               f"({os.cpu_count()} CPUs), load average at the end {load[0]:.1f} {load[1]:.1f} "
               f"{load[2]:.1f} (at the start {b.load0[0]:.1f} {b.load0[1]:.1f} "
               f"{b.load0[2]:.1f})")
    text = "\n".join(lines)
    print(text)
    print()
    print(summary)
    for e in b.errors:
        print("ERROR: " + e)
    with open(os.path.join(a.out, "loop.md"), "w") as fh:
        fh.write("## Closed loop (docs/benchmarks-loop.md)\n\n" + text + "\n\n" + summary +
                 "\n\nRatios are case / baseline. Figures are wall-clock and depend on the "
                 "machine's load.\n\n" + "\n".join(notes) + "\n")
        for e in b.errors:
            fh.write(f"\nERROR: {e}\n")
    with open(os.path.join(a.out, "loop.json"), "w") as fh:
        json.dump({"rows": rows, "runs": R, "errors": b.errors, "summary": summary,
                   "sizes": b.sizes, "steps": b.steps}, fh, indent=1)
    print(f"\nwritten: {os.path.join(a.out, 'loop.md')} (+ loop.json, loop-logs/)")


# ---- main -----------------------------------------------------------------------------------

def in_netns_setup():
    for c in NETNS_SETUP:
        subprocess.run(c, check=True)
    links = subprocess.run(["ip", "-o", "link"], stdout=subprocess.PIPE, text=True,
                           check=True).stdout.strip().splitlines()
    names = [ln.split(":")[1].strip() for ln in links]
    if names != ["lo"]:
        raise SystemExit(f"bench_loop: the namespace has interfaces {names}, not only lo: "
                         "refusing to send traffic")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", required=True, help="Release build tree with hf-plant and "
                    "hf-controller (tools/bench: build/host-release)")
    ap.add_argument("--out", required=True, help="output directory (loop.md, loop.json)")
    ap.add_argument("--scenario", default=os.path.join(ROOT, "config", "scenarios",
                                                       "tanker_env1_all.toml"))
    ap.add_argument("--sim-s", type=float, default=float(os.environ.get("HF_BENCH_LOOP_SIM_S",
                                                                        0)),
                    help="simulated seconds (default the scenario's duration_s; also "
                    "HF_BENCH_LOOP_SIM_S)")
    ap.add_argument("--repeat", type=int, default=int(os.environ.get("HF_BENCH_LOOP_REPEAT", 3)))
    ap.add_argument("--rt-s", type=float, default=float(os.environ.get("HF_BENCH_RT_S", 60)),
                    help="seconds of each real-time run (default 60, HF_BENCH_RT_S); 0 = skip")
    ap.add_argument("--rt-hz", type=float, default=float(os.environ.get("HF_BENCH_RT_HZ", 0)),
                    help="real-time rate (default the scenario's measurement rate)")
    ap.add_argument("--rt-cpu", type=int, default=None, help="CPU for the real-time runs "
                    "(default the last one)")
    ap.add_argument("--target-s", type=float, default=5.0, help="lockstep wall-time target for "
                    "3 h simulated (pro rata for --sim-s)")
    ap.add_argument("--strict", action="store_true", help="exit 1 on a MISS too")
    ap.add_argument("--in-netns", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    a.build, a.out, a.scenario = map(os.path.abspath, (a.build, a.out, a.scenario))

    if not a.in_netns:
        for exe in ("plant_sim/app/hf-plant", "firmware/app/hf-controller"):
            if not os.access(os.path.join(a.build, exe), os.X_OK):
                print(f"bench_loop: {exe} not built in {a.build}", file=sys.stderr)
                return 1
        if a.rt_s > 0 and not shutil.which("cyclictest"):
            print("bench_loop: cyclictest missing (Debian rt-tests; tools/setup installs it)",
                  file=sys.stderr)
            return 1
        lcm_prefix = os.environ.get("HF_LCM_PREFIX", "")
        if not lcm_prefix:
            print("bench_loop: HF_LCM_PREFIX not set (source tools/common.sh)", file=sys.stderr)
            return 1
        build_probes(a.build, lcm_prefix)
        return subprocess.run(["unshare", "-n", sys.executable, os.path.abspath(__file__),
                               "--in-netns"] + sys.argv[1:]).returncode

    in_netns_setup()
    t0 = time.time()
    out = os.path.join(a.build, "bench_loop")
    b = Bench(a, (os.path.join(out, "loop_udp"), os.path.join(out, "loop_lcm")))
    b.scenario_name = os.path.splitext(os.path.basename(a.scenario))[0]
    b.load0 = os.getloadavg()
    try:
        for rep in range(max(1, a.repeat)):
            b.record("closed", lambda: b.run_closed(rep))
            b.record("open", lambda: b.run_open(rep))
            b.record("echo_plant", lambda: b.run_echo_plant(rep))
            b.record("rtt_ctl", lambda: b.run_rtt_controller(rep))
            b.record("rtt_echo", lambda: b.run_rtt_echo(rep))
            b.record("udp", lambda: b.run_udp(rep))
            log(f"round {rep + 1}/{a.repeat} done")
        if a.rt_s > 0:
            b.record("rt_idle", lambda: b.run_rt(None))
            b.record("rt_loaded", lambda: b.run_rt("loaded"))
    finally:
        b.procs.stop_all()
    rows = make_rows(b)
    write_report(b, rows, t0)
    miss = any(r["result"] == "MISS" for r in rows)
    return 1 if b.errors or (a.strict and miss) else 0


if __name__ == "__main__":
    sys.exit(main())
