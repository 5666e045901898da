"""tools/hil: the closed loop with the thruster commands and feedback on a CAN bus (vcan) and the
vessel state over LCM: hf-plant --can IFACE (emulated drives) and hf-controller --can IFACE in
lockstep. Where the kernel has vcan it runs directly, in its own network namespace with its own
vcan0; elsewhere (no AF_CAN) inside the CAN VM (tools/vm/run), which hands the files back.

usage: tools/hil SCENARIO.toml [--duration S] [--out DIR] [--build DIR] [--warmup S] [--window S]
                 [--reply-timeout S] [--plant-args STR] [--controller-args STR]
                 [--kill-controller-at S] [--inject KIND:THRUSTER_ID:AT_S]...
                 [--can-fd] [--controller EXE] [--where auto|direct|vm] [--no-report] [--quiet]
       tools/hil --batch BATCH.json --out DIR [--where ...]   (several runs, one VM boot)
       tools/hil ... --prepare; tools/hil --run-batch DIR/hil-batch.json --where W;
       tools/hil --finish DIR   (the three steps apart: plan, run where the CAN interface is,
                                 summarise; the middle one imports no numpy, for the VM)

Writes to DIR (default out/hil/<scenario>/): candump.log (candump -L, every frame on the bus),
lcm.log (hfsim.recorder), truth.csv, plant.json (hf-plant --summary-json), summary.json
(holdfast.run/1, docs/run-summary.md, plus "transport": "can" and a "can" object with the
counters of both sides), report.md with its plots (tools/hfsim/report.py) and a CAN section.
docs/hil.md has the details.
"""
import argparse
import json
import math
import os
import re
import shlex
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
IFACE = "vcan0"
# as tools/hfsim/run.py (which imports numpy: not imported by --run-batch, for the VM's sake)
NETNS_SETUP = "ip link set lo up && ip link set lo multicast on && ip route add 239.0.0.0/8 dev lo"


class _LazyRun:
    """tools/hfsim/run.py, imported on first use."""

    def __getattr__(self, name):
        from . import run
        return getattr(run, name)


simrun = _LazyRun()
DEFAULT_REPLY_TIMEOUT_S = 30.0  # wall clock; the emulated machine is slow and shared
VM_TIMEOUT_S = 7200


# ---- where: directly (vcan in this kernel) or in the VM --------------------------------------
def vcan_here():
    """True when this kernel can make a vcan interface: tried in a throw-away network
    namespace (modprobe vcan first, as root)."""
    if os.environ.get("HF_IN_VM") == "1":
        return True
    if os.geteuid() == 0:
        subprocess.run(["modprobe", "-q", "vcan"], capture_output=True)
    try:
        r = subprocess.run(["unshare", "-n", "sh", "-c", "ip link add dev hfprobe0 type vcan"],
                           capture_output=True, timeout=30)
        return r.returncode == 0
    except (OSError, subprocess.SubprocessError):
        return False


def run_batch_inner(batch_path, root_out, where, quiet, vm_timeout_s):
    """Runs hfsim.hil_inner on the batch: in a fresh network namespace with vcan0 (direct),
    in the VM, or here when already inside the VM. Returns (exit code, VM info)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [os.path.join(ROOT, "tools"),
                                                      env.get("PYTHONPATH", "")]))
    inner = [sys.executable, "-m", "hfsim.hil_inner", batch_path]
    info = {"where": where}
    t0 = time.monotonic()
    if where == "here":
        rc = subprocess.run(inner, env=env).returncode
    elif where == "direct":
        setup = (NETNS_SETUP + f" && ip link add dev {IFACE} type vcan && "
                 f"ip link set up {IFACE} && exec " + " ".join(map(shlex.quote, inner)))
        rc = subprocess.run(["unshare", "-n", "sh", "-c", setup], env=env).returncode
    else:
        cmd = [os.path.join(ROOT, "tools/vm/run"), "--out", root_out, "--timeout",
               str(int(vm_timeout_s)), "--"] + inner
        p = subprocess.run(cmd, env=env, stderr=subprocess.PIPE, text=True)
        rc = p.returncode
        sys.stderr.write(p.stderr)
        m = re.search(r"tools/vm/run: (.*?), setup ([\d.]+) s, guest ready at ([\d.na]+) s, "
                      r"command ([\d.?]+) s, total ([\d.]+) s wall", p.stderr)
        if m:
            fl = lambda x: float(x) if re.match(r"^[\d.]+$", x) else None  # noqa: E731
            info.update({"accel": m.group(1), "setup_s": fl(m.group(2)),
                         "guest_ready_s": fl(m.group(3)), "command_s": fl(m.group(4)),
                         "total_wall_s": fl(m.group(5))})
    info["wall_s"] = time.monotonic() - t0
    info["rc"] = rc
    return rc, info


# ---- parsing the counters -------------------------------------------------------------------
def parse_controller_can(text):
    """The controller summary's `can ...` lines (docs/can.md "Counters") as numbers:
    {"tx": {"frames": N, "commands": N, ...}, "rx": {...}, ..., "lines": [...]}."""
    out = {"lines": []}
    for line in text.splitlines():
        m = re.match(r"\s+can (\w+)\s{2,}(.*)$", line)
        if not m:
            continue
        key, rest = m.group(1), m.group(2)
        out["lines"].append(line.strip())
        d = {}
        if key == "latency":
            for name in ("p50", "p99", "max"):
                mm = re.search(rf"{name} (-?[\d.]+) us", rest)
                if mm:
                    d[f"{name}_us"] = float(mm.group(1))
            mm = re.search(r"\((\d+) own frames", rest)
            if mm:
                d["own_frames"] = int(mm.group(1))
        else:
            for mm in re.finditer(r"([A-Za-z][A-Za-z /-]*?)\s+(-?\d+(?:\.\d+)?)(?![\w.])", rest):
                name = re.split(r"[(),;:]", mm.group(1))[-1].strip().replace(" ", "_")
                if name and name not in d:
                    d[name] = float(mm.group(2)) if "." in mm.group(2) else int(mm.group(2))
            if key == "" or not d:
                d["text"] = rest
        out[key] = d
    return out


def candump_counts(path):
    """Frames of candump.log by kind and identifier."""
    kinds = {"heartbeat": 0, "command": 0, "feedback": 0, "status": 0, "other": 0}
    per_id = {}
    first = last = None
    n = n_fd = 0
    try:
        with open(path) as f:
            for line in f:
                m = re.match(r"\((\d+\.\d+)\) \S+ ([0-9A-Fa-f]+)#", line)
                if not m:
                    continue
                n += 1
                n_fd += "##" in line
                t = float(m.group(1))
                first = t if first is None else first
                last = t
                i = int(m.group(2), 16)
                per_id[f"{i:03X}"] = per_id.get(f"{i:03X}", 0) + 1
                k = ("heartbeat" if i == 0x080 else "command" if 0x100 <= i < 0x110 else
                     "feedback" if 0x180 <= i < 0x190 else "status" if 0x200 <= i < 0x210 else
                     "other")
                kinds[k] += 1
    except OSError:
        return {"error": f"no {os.path.basename(path)}"}
    span = (last - first) if n > 1 else 0.0
    return {"frames": n, "fd_frames": n_fd, "by_kind": kinds, "by_id": dict(sorted(per_id.items())),
            "span_wall_s": span, "mean_rate_fps": n / span if span > 0 else None}


# ---- one run after the processes: summary.json and the report ---------------------------------
class _Args:
    """What hfsim.run.Plan reads from its command line."""

    def __init__(self, job):
        self.duration = job.get("duration")
        self.warmup = job.get("warmup")
        self.window = job.get("window")
        self.build = job["build"]
        self.controller = job.get("controller_exe")
        self.realtime = False
        self.no_report = job.get("no_report", False)
        self.controller_args = None
        self.logger = "recorder"
        self.reply_timeout = job.get("reply_timeout")
        out = job["out"]
        self.out_for = lambda _name: out


def make_plan(job):
    return simrun.Plan(job["scenario"], _Args(job))


def inner_job(job, plan, where):
    """The hil_inner description of one run."""
    ids = {t["id"]: i for i, t in enumerate(plan.thrusters)}
    inject = []
    for it in job.get("inject", []):
        if it["thruster_id"] not in ids:
            raise ValueError(f"--inject: the vessel has no thruster id {it['thruster_id']}")
        inject.append({"kind": it["kind"], "thruster": ids[it["thruster_id"]],
                       "at_s": float(it["at_s"])})
    return {"name": plan.name if not job.get("label") else job["label"], "out": plan.out,
            "scenario": plan.scenario, "vessel": plan.vessel, "plant": plan.plant,
            "controller": plan.controller, "duration_s": plan.duration_s,
            "period_s": plan.meas_period_s, "n_thrusters": len(plan.thrusters),
            "reply_timeout_s": job.get("reply_timeout", DEFAULT_REPLY_TIMEOUT_S),
            "plant_args": job.get("plant_args", []),
            "controller_args": job.get("controller_args", []),
            "kill_controller_at_s": job.get("kill_controller_at_s"), "inject": inject,
            "can_fd": bool(job.get("can_fd")), "where": where}


def finish_job(job, plan, vm_info):
    """summary.json (hfsim.run.finish, then the CAN part) and the report's CAN section."""
    try:
        with open(os.path.join(plan.out, "procs.json")) as f:
            res = json.load(f)
    except (OSError, ValueError):
        err = ""
        try:
            with open(os.path.join(plan.out, "inner_error.txt")) as f:
                err = ": " + f.read().strip()
        except OSError:
            pass
        res = {"error": f"the run over CAN did not finish (no procs.json){err}"}
    summ = simrun.finish(plan, res)
    summ["transport"] = "can"
    try:
        with open(os.path.join(plan.out, "plant.json")) as f:
            pj = json.load(f)
        plant_can = pj.get("can")
    except (OSError, ValueError):
        plant_can = None
    try:
        with open(os.path.join(plan.out, "controller.out")) as f:
            ctrl_can = parse_controller_can(f.read())
    except OSError:
        ctrl_can = {}
    summ["can"] = {
        "iface": res.get("iface", IFACE),
        "fd": bool(job.get("can_fd")),
        "mtu": res.get("mtu"),
        "where": vm_info.get("where"),
        "controller": ctrl_can,
        "plant": plant_can,
        "bus": candump_counts(os.path.join(plan.out, "candump.log")),
        "iface_before": res.get("iface_before"),
        "iface_after": res.get("iface_after"),
        "injected": res.get("injected", []),
        "injections_missing": res.get("injections_missing", 0),
        "injector_errors": res.get("injector_errors", []),
        "controller_killed": res.get("controller_killed"),
        "barriers_answered_after_kill": res.get("barriers_answered_after_kill"),
        "candump_exit_code": res.get("candump_rc"),
    }
    summ["hil"] = {"where": vm_info.get("where"), "vm": {k: v for k, v in vm_info.items()
                                                          if k != "where"} or None,
                   "plant_cmd": res.get("plant_cmd"), "controller_cmd": res.get("controller_cmd")}
    with open(os.path.join(plan.out, "summary.json"), "w") as f:
        json.dump(summ, f, indent=1, allow_nan=True)
    rep = os.path.join(plan.out, "report.md")
    if os.path.exists(rep):
        with open(rep, "a") as f:
            f.write("\n" + "\n".join(can_report_lines(summ)) + "\n")
    return summ


def _n(d, *keys):
    for k in keys:
        if not isinstance(d, dict):
            return None
        d = d.get(k)
    return d


def can_report_lines(summ):
    c = summ["can"]
    b = c.get("bus", {})
    lines = ["## CAN (hardware-in-the-loop over " + str(c.get("iface")) +
             (" with CAN FD frames" if c.get("fd") else "") + ", " +
             {"vm": "inside the CAN VM", "direct": "directly on this kernel's vcan",
              "here": "inside the CAN VM"}.get(c.get("where"), str(c.get("where"))) + ")", ""]
    lines.append(f"- bus (candump.log): {b.get('frames')} frames, by kind {b.get('by_kind')}")
    cc = c.get("controller", {})
    for ln in cc.get("lines", []):
        lines.append(f"- controller: `{ln}`")
    pc = c.get("plant") or {}
    for d in pc.get("drives", []):
        rr = d.get("refused_by_reason", {})
        lines.append(f"- drive {d.get('index')} ({d.get('name')}): accepted {d.get('accepted')}, "
                     f"refused {d.get('refused')} ({', '.join(f'{k} {v}' for k, v in rr.items())}), "
                     f"lost {d.get('lost')}, watchdog {d.get('watchdog_trips')}, resumed "
                     f"{d.get('resumes')}, resynced {d.get('resyncs')}, feedback "
                     f"{d.get('feedback_sent')}, status "
                     f"{d.get('status_sent')}")
    for it in c.get("injected", []):
        lines.append(f"- injected {it['kind']} frame `{it['id']:03X}#{it['data']}` after tick "
                     f"{it['after_tick']} ({it['via']})")
    if c.get("controller_killed"):
        k = c["controller_killed"]
        lines.append(f"- controller killed (SIGKILL) at measurement {k['at_meas_seq']} "
                     f"({k['at_sim_s']:.1f} s); lockstep barriers answered without CAN after it: "
                     f"{c.get('barriers_answered_after_kill')}")
    vm = _n(summ, "hil", "vm")
    if vm:
        lines.append(f"- VM: {vm.get('accel')}, guest ready {vm.get('guest_ready_s')} s after "
                     f"power-on, batch {vm.get('command_s')} s, total {vm.get('total_wall_s')} s")
    return lines


# ---- command line ---------------------------------------------------------------------------
def parse_inject(s):
    m = re.match(r"^(corrupt|replay):(\d+):([\d.]+)$", s)
    if not m:
        raise argparse.ArgumentTypeError("--inject KIND:THRUSTER_ID:AT_S, KIND corrupt or replay "
                                         f"(got {s!r})")
    return {"kind": m.group(1), "thruster_id": int(m.group(2)), "at_s": float(m.group(3))}


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="tools/hil", description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario", nargs="?", metavar="SCENARIO.toml")
    ap.add_argument("--prepare", action="store_true",
                    help="write OUT/hil-batch.json and OUT/hil-jobs.json, run nothing")
    ap.add_argument("--run-batch", metavar="HIL_BATCH.json",
                    help="only run a prepared batch (--where direct|vm|here), write "
                    "hil-where.json beside it")
    ap.add_argument("--finish", metavar="DIR",
                    help="only make summary.json (and the report) of a batch run in DIR")
    ap.add_argument("--batch", help="a JSON list of runs (keys as the options below) run in one "
                    "VM boot; each run's out is relative to --out")
    ap.add_argument("--duration", type=float)
    ap.add_argument("--out")
    ap.add_argument("--build", default=os.path.join(ROOT, "build/host"))
    ap.add_argument("--warmup", type=float)
    ap.add_argument("--window", type=float)
    ap.add_argument("--reply-timeout", type=float, default=DEFAULT_REPLY_TIMEOUT_S,
                    help="the plant's lockstep reply timeout, wall-clock s (default 30: the VM "
                    "is slow)")
    ap.add_argument("--plant-args", default="", help="extra hf-plant arguments (one string)")
    ap.add_argument("--controller-args", default="", help="extra hf-controller arguments")
    ap.add_argument("--kill-controller-at", type=float, metavar="S",
                    help="SIGKILL the controller at this simulated time; the lockstep barrier "
                    "is then answered without CAN frames (the drives' watchdog test)")
    ap.add_argument("--inject", type=parse_inject, action="append", default=[],
                    metavar="KIND:THRUSTER_ID:AT_S", help="corrupt (wrong CRC, cansend) or "
                    "replay (the frame just sent) a ThrCmd of that thruster at that time")
    ap.add_argument("--can-fd", action="store_true",
                    help="CAN FD frames: vcan0 with MTU 72, --can-fd to both programs")
    ap.add_argument("--controller", metavar="EXE",
                    help="the controller program (default BUILD/firmware/app/hf-controller; e.g. "
                    "BUILD/tests/controller_app/hf-controller-heapcount)")
    ap.add_argument("--where", choices=("auto", "direct", "vm"), default="auto")
    ap.add_argument("--vm-timeout", type=float, default=VM_TIMEOUT_S)
    ap.add_argument("--no-report", action="store_true")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    if a.run_batch or a.finish:
        return a
    if bool(a.scenario) == bool(a.batch):
        ap.error("give one SCENARIO.toml or --batch BATCH.json")
    if a.batch and not a.out:
        ap.error("--batch needs --out")
    for k in ("duration", "warmup", "window", "reply_timeout", "kill_controller_at"):
        v = getattr(a, k)
        if v is not None and (not math.isfinite(v) or v < 0):
            ap.error(f"--{k.replace('_', '-')} must be a finite number >= 0")
    return a


def main(argv=None):
    a = parse_args(sys.argv[1:] if argv is None else argv)
    if a.run_batch:
        where = {"auto": "direct"}.get(a.where, a.where)
        root_out = os.path.dirname(os.path.abspath(a.run_batch))
        rc, vm_info = run_batch_inner(os.path.abspath(a.run_batch), root_out, where, a.quiet,
                                      a.vm_timeout)
        with open(os.path.join(root_out, "hil-where.json"), "w") as f:
            json.dump(vm_info, f, indent=1)
        return rc
    if a.finish:
        root_out = os.path.abspath(a.finish)
        with open(os.path.join(root_out, "hil-jobs.json")) as f:
            jobs = json.load(f)
        with open(os.path.join(root_out, "hil-where.json")) as f:
            vm_info = json.load(f)
        plans = [None if j.get("extra_cmd") else make_plan(j) for j in jobs]
        return finish_all(a, jobs, plans, vm_info["rc"] == 0, vm_info)
    if a.batch:
        with open(a.batch) as f:
            jobs = json.load(f)
        root_out = os.path.abspath(a.out)
        for j in jobs:
            j.setdefault("build", os.path.abspath(a.build))
            j["out"] = os.path.join(root_out, j["out"])
            j.setdefault("reply_timeout", a.reply_timeout)
    else:
        name = os.path.splitext(os.path.basename(a.scenario))[0]
        root_out = os.path.abspath(a.out or os.path.join(ROOT, "out/hil", name))
        jobs = [{"scenario": a.scenario, "duration": a.duration, "warmup": a.warmup,
                 "window": a.window, "build": os.path.abspath(a.build), "out": root_out,
                 "reply_timeout": a.reply_timeout, "plant_args": shlex.split(a.plant_args),
                 "controller_args": shlex.split(a.controller_args),
                 "kill_controller_at_s": a.kill_controller_at, "inject": a.inject,
                 "no_report": a.no_report, "can_fd": a.can_fd,
                 "controller_exe": a.controller}]
    plans, inner = [], []
    where = a.where
    if where == "auto":
        where = "here" if os.environ.get("HF_IN_VM") == "1" else \
            ("direct" if vcan_here() else "vm")
    for j in jobs:
        if j.get("extra_cmd"):
            plans.append(None)
            inner.append({"name": j.get("label", "extra"), "out": j["out"],
                          "extra_cmd": j["extra_cmd"]})
            continue
        j["scenario"] = os.path.abspath(j["scenario"])
        try:
            p = make_plan(j)
        except (OSError, KeyError, ValueError) as e:
            print(f"tools/hil: {j['scenario']}: {type(e).__name__}: {e}", file=sys.stderr)
            return 2
        for exe in (p.plant, p.controller):
            if not os.access(exe, os.X_OK):
                print(f"tools/hil: {exe}: not found (build it, or --build)", file=sys.stderr)
                return 1
        if where == "vm" and not (p.out + "/").startswith(root_out + "/"):
            print(f"tools/hil: {p.out} is not inside {root_out}", file=sys.stderr)
            return 2
        plans.append(p)
        inner.append(inner_job(j, p, where))
    os.makedirs(root_out, exist_ok=True)
    for p in plans:
        if p is not None:
            os.makedirs(p.out, exist_ok=True)
            for fn in ("procs.json", "summary.json", "inner_error.txt"):
                if os.path.exists(os.path.join(p.out, fn)):
                    os.remove(os.path.join(p.out, fn))
    batch_path = os.path.join(root_out, "hil-batch.json")
    with open(batch_path, "w") as f:
        json.dump({"iface": IFACE, "lcm_url": simrun.URL, "jobs": inner}, f, indent=1)
    if a.prepare:
        with open(os.path.join(root_out, "hil-jobs.json"), "w") as f:
            json.dump(jobs, f, indent=1)
        return 0
    if not a.quiet:
        print(f"tools/hil: {len(inner)} run(s) over {IFACE}, "
              f"{'in the CAN VM' if where == 'vm' else 'directly (vcan)' if where == 'direct' else 'here'}",
              file=sys.stderr)
    rc, vm_info = run_batch_inner(batch_path, root_out, where, a.quiet, a.vm_timeout)
    with open(os.path.join(root_out, "hil-where.json"), "w") as f:
        json.dump(vm_info, f, indent=1)
    return finish_all(a, jobs, plans, rc == 0, vm_info)


def finish_all(a, jobs, plans, ok, vm_info):
    """summary.json and the report of every run of the batch; 0 when all went well."""
    summaries = []
    for j, p in zip(jobs, plans):
        if p is None:
            continue
        s = finish_job(j, p, vm_info)
        summaries.append(s)
        if s.get("error") or s["plant"].get("exit_code") != 0:
            ok = False
    if summaries and not a.quiet:
        # (matplotlib comes with the report module: slow to import inside the emulated VM)
        from .report import statistics_table
        print(statistics_table(summaries))
        for p in plans:
            if p is not None:
                rel = os.path.relpath(p.out, os.getcwd())
                print(f"{p.name}: {p.out if rel.startswith('..') else rel}/"
                      f"{'summary.json' if p.report is False else 'report.md'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
