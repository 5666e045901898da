#!/usr/bin/env python3
"""tools/bench_can.py: the CAN transport on vcan (docs/benchmarks-can.md).

Figures, each beside a baseline measured in the same run:
  - frames per second the transport (can/hf_can_socket + can/hf_can_codec: ThrCmd frames with
    Counter and CRC, read back by a separate process that unpacks and sequence-checks them;
    tests/hil/hf_can_bench) sustains without loss, against can-utils cangen -> candump;
  - command latency from the controller's tick to the frame on the wire: hf-controller
    --can-latency in the closed loop (tanker Env-I over CAN, tools/hil), p50 / p99 / max, against
    the bare write -> receive-timestamp latency of one socket (hf_can_bench latency);
  - the closed loop's bus traffic (frames/s of candump.log, simulated seconds per wall second);
  - CAN FD against classic CAN in the same boot (vcan0 at MTU 72): frames/s and payload bytes/s
    of the transport without loss, the same 8-byte frames as struct canfd_frame (FDF + BRS);
  - the CAN VM's boot-and-run overhead (tools/vm/run -- true), apart from the figures above.
Where the kernel has vcan everything runs directly (no VM line). Wall-clock figures on a shared
machine vary from run to run; the baseline beside each figure is from the same moment.

usage: tools/bench_can.py [--build DIR] [--out DIR] [--frames N] [--duration S] [--json FILE]
                          [--md FILE]
"""
import argparse
import json
import os
import re
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def run(cmd, **kw):
    return subprocess.run(cmd, text=True, capture_output=True, **kw)


def vm_overhead():
    """tools/vm/run -- true: power-on to the command's start, and the whole call."""
    p = run([os.path.join(ROOT, "tools/vm/run"), "--", "true"], cwd=ROOT)
    m = re.search(r"setup ([\d.]+) s, guest ready at ([\d.]+) s, command ([\d.?]+) s, total "
                  r"([\d.]+) s wall", p.stderr)
    if p.returncode != 0 or not m:
        return {"error": f"tools/vm/run exit {p.returncode}: {p.stderr.strip()[-300:]}"}
    return {"setup_s": float(m.group(1)), "guest_ready_s": float(m.group(2)),
            "command_s": float(m.group(3)) if m.group(3) != "?" else None,
            "total_s": float(m.group(4))}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="tools/bench_can.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build/host"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out/bench-can"))
    ap.add_argument("--frames", type=int, default=5000, help="frames per rate trial")
    ap.add_argument("--duration", type=float, default=120.0, help="simulated s of the closed loop")
    ap.add_argument("--json", help="also write the figures here")
    ap.add_argument("--md", help="also write the table (markdown) here")
    a = ap.parse_args(argv)
    build, out = os.path.abspath(a.build), os.path.abspath(a.out)
    exe = os.path.join(build, "tests/hil/hf_can_bench")
    for f in (exe, os.path.join(build, "plant_sim/app/hf-plant"),
              os.path.join(build, "firmware/app/hf-controller")):
        if not os.access(f, os.X_OK):
            print(f"tools/bench_can.py: {f} missing (build the host preset)", file=sys.stderr)
            return 1
    subprocess.run(["rm", "-rf", out])
    os.makedirs(out)
    batch = [{"label": "bench", "out": "extra_bench",
              "extra_cmd": ["bash", os.path.join(ROOT, "tests/hil/bench_inner.sh"), exe, "vcan0",
                            str(a.frames)]},
             {"label": "loop", "scenario": os.path.join(ROOT, "config/scenarios/tanker_env1_all.toml"),
              "out": "loop", "duration": a.duration, "warmup": 0, "window": a.duration,
              "no_report": True, "controller_args": ["--can-latency"]}]
    with open(os.path.join(out, "batch.json"), "w") as f:
        json.dump(batch, f)
    p = run([os.path.join(ROOT, "tools/hil"), "--batch", os.path.join(out, "batch.json"), "--out",
             out, "--build", build, "--quiet"], cwd=ROOT)
    with open(os.path.join(out, "hil.log"), "w") as f:
        f.write(p.stdout + p.stderr)
    res = {"hil_exit": p.returncode}
    try:
        with open(os.path.join(out, "hil-where.json")) as f:
            res["where"] = json.load(f)
    except (OSError, ValueError):
        res["where"] = {}
    trials = []
    try:
        with open(os.path.join(out, "extra_bench/extra.out")) as f:
            for line in f:
                if line.startswith("{"):
                    trials.append(json.loads(line))
    except (OSError, ValueError) as e:
        res["bench_error"] = str(e)
    res["trials"] = trials
    raw = [t for t in trials if t["mode"] == "raw"]
    trn = [t for t in trials if t["mode"] == "rate" and t.get("section") != "fd"]
    fdt = [t for t in trials if t["mode"] == "rate" and t.get("section") == "fd"]
    lat = next((t for t in trials if t["mode"] == "latency"), {})
    ok_raw = [t for t in raw if t["received"] == t["sent"]]
    ok_trn = [t for t in trn if t["missing"] == 0 and t["counter_gaps"] == 0 and
              t["refused"] == 0 and t["dropped_at_sender"] == 0 and t["sent"] == t["frames"]]
    res["raw_lossless_fps"] = max((t["tx_fps"] for t in ok_raw), default=None)
    res["raw_max_fps"] = max((t["tx_fps"] for t in raw), default=None)
    res["transport_lossless_fps"] = max((t["tx_fps"] for t in ok_trn), default=None)
    res["transport_max_fps"] = max((t["tx_fps"] for t in trn), default=None)

    def lossless(t):
        return (t["missing"] == 0 and t["counter_gaps"] == 0 and t["refused"] == 0 and
                t["dropped_at_sender"] == 0 and t.get("tx_errors", 0) == 0 and
                t["sent"] == t["frames"] and (not t.get("fd") or t.get("received_fd") == t["received"]))
    for kind, is_fd in (("classic", False), ("fd", True)):
        ok = [t for t in fdt if bool(t.get("fd")) == is_fd and lossless(t)]
        best = max(ok, key=lambda t: t["tx_fps"], default=None)
        res[f"mtu72_{kind}_lossless_fps"] = best["tx_fps"] if best else None
        res[f"mtu72_{kind}_lossless_payload_Bps"] = best["tx_fps"] * 8 if best else None
        res[f"mtu72_{kind}_socket_Bps"] = best["tx_fps"] * (72 if is_fd else 16) if best else None
    res["socket_latency"] = lat
    try:
        with open(os.path.join(out, "loop/summary.json")) as f:
            s = json.load(f)
        res["loop"] = {"latency": s["can"]["controller"].get("latency"),
                       "bus": s["can"]["bus"], "sim_s": s.get("sim_s"), "wall_s": s.get("wall_s"),
                       "lockstep_on_time": s.get("lockstep_on_time")}
    except (OSError, ValueError, KeyError) as e:
        res["loop"] = {"error": f"{type(e).__name__}: {e}"}
    res["vm_overhead"] = vm_overhead() if res["where"].get("where") == "vm" else None

    def f(x, fmt="{:.0f}"):
        return "-" if x is None else fmt.format(x)
    lp = res["loop"].get("latency") or {}
    bus = res["loop"].get("bus") or {}
    lines = []

    def emit(x=""):
        print(x)
        lines.append(x)
    where = res["where"].get("where")
    emit(f"CAN transport on vcan0 ({'inside the CAN VM, ' + str(res['where'].get('accel')) if where == 'vm' else 'directly'})")
    emit("| figure | holdfast | baseline (same run) |")
    emit("|---|---|---|")
    emit(f"| frames/s without loss | {f(res['transport_lossless_fps'])} (hf_can_socket + codec, "
          f"separate receiver checking CRC and Counter) | {f(res['raw_lossless_fps'])} "
          "(cangen -> candump) |")
    emit(f"| frames/s, fastest trial (loss allowed) | {f(res['transport_max_fps'])} | "
          f"{f(res['raw_max_fps'])} |")
    emit(f"| tick -> wire latency p50 / p99 / max, us | {f(lp.get('p50_us'))} / "
          f"{f(lp.get('p99_us'))} / {f(lp.get('max_us'))} (hf-controller --can-latency, "
          f"{lp.get('own_frames')} frames, closed loop) | {f(lat.get('p50_us'), '{:.1f}')} / "
          f"{f(lat.get('p99_us'), '{:.1f}')} / {f(lat.get('max_us'), '{:.1f}')} (write -> receive "
          "timestamp, one socket) |")
    if fdt:
        emit(f"| CAN FD, frames/s without loss (same boot, vcan0 MTU 72) | FD: "
             f"{f(res['mtu72_fd_lossless_fps'])} frames/s, {f(res['mtu72_fd_lossless_payload_Bps'])} "
             f"payload B/s ({f(res['mtu72_fd_socket_Bps'])} B/s through the socket, 72 per frame) | "
             f"classic: {f(res['mtu72_classic_lossless_fps'])} frames/s, "
             f"{f(res['mtu72_classic_lossless_payload_Bps'])} payload B/s "
             f"({f(res['mtu72_classic_socket_Bps'])} B/s, 16 per frame) |")
    emit(f"| closed loop over CAN | {bus.get('frames')} frames, "
          f"{f(bus.get('mean_rate_fps'))} frames/s; {f(res['loop'].get('sim_s'))} s simulated in "
          f"{f(res['loop'].get('wall_s'), '{:.1f}')} s | |")
    vo = res["vm_overhead"]
    if vo:
        emit(f"VM boot-and-run overhead (tools/vm/run -- true): guest ready {f(vo.get('guest_ready_s'), '{:.1f}')} s "
              f"after power-on, total {f(vo.get('total_s'), '{:.1f}')} s wall "
              f"(setup {f(vo.get('setup_s'), '{:.1f}')} s); batch above: guest ready "
              f"{res['where'].get('guest_ready_s')} s, {res['where'].get('command_s')} s in the VM, "
              f"total {res['where'].get('total_wall_s')} s")
    emit("trials:")
    for t in raw:
        emit(f"  raw gap {t['gap_ms']} ms: {t['sent']} sent, {t['received']} received, "
              f"{t['tx_fps']:.0f} frames/s")
    for t in trn:
        emit(f"  transport target {t['target_fps']:.0f}/s: sent {t['sent']} at {t['tx_fps']:.0f}/s, "
              f"received {t['received']} ({t['rx_fps']:.0f}/s), missing {t['missing']}, counter gaps "
              f"{t['counter_gaps']}, refused {t['refused']}, dropped at sender {t['dropped_at_sender']}")
    for t in fdt:
        emit(f"  {'FD' if t.get('fd') else 'classic'} (MTU 72) target {t['target_fps']:.0f}/s: sent "
             f"{t['sent']} at {t['tx_fps']:.0f}/s, received {t['received']} (FD {t.get('received_fd')}, "
             f"{t['rx_fps']:.0f}/s, {t.get('rx_payload_bytes_s', 0):.0f} payload B/s), missing "
             f"{t['missing']}, counter gaps {t['counter_gaps']}, refused {t['refused']}, dropped at "
             f"sender {t['dropped_at_sender']}, write errors {t.get('tx_errors')}")
    if a.md:
        with open(a.md, "w") as fh:
            fh.write("## CAN transport (tools/bench_can.py, docs/benchmarks-can.md)\n\n" +
                     "\n".join(lines) + "\n")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(res, fh, indent=1)
    with open(os.path.join(out, "bench_can.json"), "w") as fh:
        json.dump(res, fh, indent=1)
    good = res["transport_lossless_fps"] is not None and lp.get("p50_us") is not None
    return 0 if good else 1


if __name__ == "__main__":
    sys.exit(main())
