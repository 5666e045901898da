#!/usr/bin/env python3
"""Allocation demo: thrust-capability footprints of both vessels, healthy and with failures.

For every direction theta of a horizontal force (no yaw moment), bisect on the magnitude to find the
largest force the allocator can deliver exactly (|T f - tau| small), calling `hf-core alloc --json`,
the core's stable command-line interface. Writes capability plots (PNG) and a markdown table.

usage: demo_alloc.py --hf-core PATH --out DIR [--step-deg 5]
"""
import argparse
import json
import math
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

CASES = {
    "shuttle_tanker": [
        ("all thrusters", []),
        ("worst single failure: group 1 (No.1 + No.3)", ["--failed-group", "1"]),
        ("No.6 main propeller failed", ["--failed", "6"]),
    ],
    "rov_ukwial": [
        ("all thrusters", []),
        ("thruster 3 failed ([ROV-Walsh] Fig. 6)", ["--failed", "3"]),
        ("thruster 2 failed", ["--failed", "2"]),
    ],
}


def alloc(hf_core, vessel, tau, extra):
    cmd = [hf_core, "alloc", "--vessel", vessel, "--tau", ",".join(repr(float(t)) for t in tau), "--json"]
    res = subprocess.run(cmd + extra, capture_output=True, text=True, check=False)
    if res.returncode != 0:
        sys.exit(f"demo_alloc: {' '.join(cmd + extra)} failed: {res.stderr.strip()}")
    return json.loads(res.stdout)


def feasible(out, tau):
    scale = max(1.0, max(abs(t) for t in tau))
    err = max(abs(a - t) for a, t in zip(out["tau_achieved"], tau))
    return err <= 1e-6 * scale


def capability(hf_core, vessel, extra, theta, hi):
    lo = 0.0
    for _ in range(16):
        mid = 0.5 * (lo + hi)
        tau = [mid * math.cos(theta), mid * math.sin(theta), 0.0]
        if feasible(alloc(hf_core, vessel, tau, extra), tau):
            lo = mid
        else:
            hi = mid
    return lo


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hf-core", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--step-deg", type=float, default=5.0)
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    thetas = [math.radians(d) for d in frange(0.0, 360.0, args.step_deg)]
    rows = []
    for name, cases in CASES.items():
        vessel = os.path.join(ROOT, "config", "vessels", name + ".toml")
        desc = json.loads(subprocess.run([args.hf_core, "describe", "--vessel", vessel, "--json"],
                                         capture_output=True, text=True, check=True).stdout)
        total = sum(t.get("max_thrust_fwd_N", 0.0) for t in desc["thrusters"]) or 1e7
        fig = plt.figure(figsize=(6.4, 6.4))
        ax = fig.add_subplot(projection="polar")
        ax.set_theta_zero_location("N")   # bow up
        ax.set_theta_direction(-1)        # clockwise: starboard to the right
        for (label, extra), style in zip(cases, ("-", "--", ":")):
            print(f"[demo] capability {name}: {label}", flush=True)
            with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
                caps = list(pool.map(lambda th: capability(args.hf_core, vessel, extra, th, total), thetas))
            kn = [c / 1e3 for c in caps]
            ax.plot(thetas + thetas[:1], kn + kn[:1], ls=style, lw=1.6, label=label)
            rows.append((name, label, caps[0], caps[len(caps) // 4], min(caps)))
        ax.set_title(f"{name}: largest force with zero yaw moment [kN]\n(bow up, starboard right)")
        ax.legend(loc="lower center", bbox_to_anchor=(0.5, -0.25), fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(args.out, f"capability_{name}.png"), dpi=110)
        plt.close(fig)
    with open(os.path.join(args.out, "capability.md"), "w") as fh:
        fh.write("| vessel | case | surge ahead [kN] | sway to starboard [kN] | weakest direction [kN] |\n")
        fh.write("|---|---|---:|---:|---:|\n")
        for v, lab, ahead, stbd, weakest in rows:
            fh.write(f"| {v} | {lab} | {ahead/1e3:.2f} | {stbd/1e3:.2f} | {weakest/1e3:.2f} |\n")
    print(open(os.path.join(args.out, "capability.md")).read())


def frange(a, b, s):
    x = a
    while x < b - 1e-9:
        yield x
        x += s


if __name__ == "__main__":
    main()
