#!/usr/bin/env python3
"""Worst-case CAN bus load of the holdfast thruster protocol (can/holdfast.dbc, docs/can.md).

For each vessel file (config/vessels/*.toml, read with tomllib) it takes the number of thrusters
and the control rates, and prints a Markdown table of the bus load at 500 kbit/s and 1 Mbit/s:

  per control period: one ThrCmd and one ThrFb per thruster;
  plus CtrlHeartbeat at 10 Hz and one DrvStatus per thruster at 1 Hz.

Frame length: classic CAN, 11-bit identifier, n = 8 data bytes, worst-case bit stuffing
(Tindell / Davis et al., "Controller Area Network (CAN) schedulability analysis"):
    bits(n) = 47 + 8 n + floor((34 + 8 n - 1) / 4)        = 135 bits for n = 8
(47 = 34 stuffable header/CRC bits + 13 unstuffed: CRC delimiter, ACK, EOF, 3-bit intermission).

Control rates of a vessel: vessel files carry no control rate (hf-controller's real-time default
is 10 Hz), so the table shows the rates the repository does define for each vessel: its fastest
measurement (the vessel file's heading_rate_hz, the rate new data arrives in real time), its
scenarios' lockstep measurement rate (1 / meas_period_s of config/scenarios/*.toml naming that
vessel), and --rate-hz extras (default 100 and 1000 Hz) to show the headroom. A second table
gives the highest control rate that keeps the bus at or below --max-load (default 50 %).

    tools/can_busload.py [--vessels DIR] [--scenarios DIR] [--rate-hz F ...] [--max-load P]
"""
import argparse
import glob
import math
import os
import sys
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
BITRATES = (500_000, 1_000_000)
HEARTBEAT_HZ = 10.0
DRV_STATUS_HZ = 1.0
DLC = 8


def frame_bits(n_bytes, extended=False):
    """Worst-case bits of a classic CAN data frame with n_bytes of data, stuffing included."""
    g = 54 if extended else 34  # stuffable bits before the data and CRC (11- / 29-bit id)
    return g + 13 + 8 * n_bytes + (g + 8 * n_bytes - 1) // 4


def frames_per_s(n_thr, rate_hz):
    """Frames per second of the protocol for n_thr thrusters at a control rate."""
    return 2 * n_thr * rate_hz + HEARTBEAT_HZ + n_thr * DRV_STATUS_HZ


def bus_load(n_thr, rate_hz, bitrate):
    """Fraction of the bus the protocol takes (worst-case stuffing)."""
    return frames_per_s(n_thr, rate_hz) * frame_bits(DLC) / bitrate


def max_rate(n_thr, bitrate, max_load):
    """Highest control rate with bus_load <= max_load, Hz (0 if the fixed traffic alone is over)."""
    fixed = (HEARTBEAT_HZ + n_thr * DRV_STATUS_HZ) * frame_bits(DLC)
    per_hz = 2 * n_thr * frame_bits(DLC)
    return max(0.0, (max_load * bitrate - fixed) / per_hz)


def vessel_rates(vessels_dir, scenarios_dir):
    """[(vessel name, thrusters, [(rate Hz, source), ...])] from the vessel and scenario files."""
    out = []
    scen = []
    for p in sorted(glob.glob(os.path.join(scenarios_dir, "*.toml"))):
        with open(p, "rb") as f:
            s = tomllib.load(f).get("scenario", {})
        if "vessel" in s and "meas_period_s" in s:
            vpath = os.path.normpath(os.path.join(os.path.dirname(p), s["vessel"]))
            scen.append((vpath, float(s["meas_period_s"])))
    for p in sorted(glob.glob(os.path.join(vessels_dir, "*.toml"))):
        with open(p, "rb") as f:
            v = tomllib.load(f)
        name = v["vessel"]["name"]
        n_thr = len(v.get("thruster", []))
        rates = []
        hz = v.get("plant", {}).get("sensors", {}).get("heading_rate_hz")
        if hz:
            rates.append((float(hz), "fastest measurement (vessel file)"))
        periods = sorted({t for vp, t in scen if vp == os.path.normpath(p)})
        for t in periods:
            r = 1.0 / t
            same = [i for i, (x, _) in enumerate(rates) if math.isclose(r, x)]
            if same:
                rates[same[0]] = (r, rates[same[0]][1] + "; lockstep measurement (scenarios)")
            else:
                rates.append((r, "lockstep measurement (scenarios)"))
        out.append((name, n_thr, rates))
    return out


def table(vessels, extra_rates):
    lines = ["| vessel | thrusters | control rate | rate source | frames/s | bit/s (worst case) "
             "| load 500 kbit/s | load 1 Mbit/s | one cycle's frames at 1 Mbit/s |",
             "|---|---:|---:|---|---:|---:|---:|---:|---:|"]
    for name, n_thr, rates in vessels:
        rows = list(rates) + [(r, "headroom") for r in extra_rates
                              if all(not math.isclose(r, x) for x, _ in rates)]
        for rate, src in sorted(rows):
            fps = frames_per_s(n_thr, rate)
            bps = fps * frame_bits(DLC)
            # one control period's commands and feedback back to back, microseconds
            cycle_us = 2 * n_thr * frame_bits(DLC) * 1e6 / BITRATES[1]
            loads = [bus_load(n_thr, rate, b) for b in BITRATES]
            lines.append(f"| {name} | {n_thr} | {rate:g} Hz | {src} | {fps:.0f} | {bps:.0f} | "
                         f"{loads[0]:.2%} | {loads[1]:.2%} | {cycle_us:.0f} us "
                         f"({cycle_us * rate / 1e6:.1%} of the period) |")
    return "\n".join(lines)


def limits(vessels, max_load):
    lines = [f"| vessel | thrusters | highest control rate at {max_load:.0%} load, 500 kbit/s "
             "| 1 Mbit/s |",
             "|---|---:|---:|---:|"]
    for name, n_thr, _ in vessels:
        mr = [max_rate(n_thr, b, max_load) for b in BITRATES]
        lines.append(f"| {name} | {n_thr} | {mr[0]:.0f} Hz | {mr[1]:.0f} Hz |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--vessels", default=os.path.join(ROOT, "config", "vessels"))
    ap.add_argument("--scenarios", default=os.path.join(ROOT, "config", "scenarios"))
    ap.add_argument("--rate-hz", type=float, action="append",
                    help="extra control rates to show (default 100 and 1000)")
    ap.add_argument("--max-load", type=float, default=0.5,
                    help="bus load limit for the last column, 0..1 (default 0.5)")
    a = ap.parse_args(argv)
    if not 0.0 < a.max_load <= 1.0:
        ap.error("--max-load must be in (0, 1]")
    extra = a.rate_hz if a.rate_hz else [100.0, 1000.0]
    if any(not (r > 0.0 and math.isfinite(r)) for r in extra):
        ap.error("--rate-hz must be positive")
    vessels = vessel_rates(a.vessels, a.scenarios)
    if not vessels:
        print(f"can_busload: no vessel files in {a.vessels}", file=sys.stderr)
        return 1
    print(f"Classic CAN, 11-bit identifiers, 8 data bytes: {frame_bits(DLC)} bits per frame "
          f"worst case (47 + 8n + floor((34 + 8n - 1)/4)); per control period one ThrCmd and one "
          f"ThrFb per thruster, plus CtrlHeartbeat {HEARTBEAT_HZ:g} Hz and DrvStatus "
          f"{DRV_STATUS_HZ:g} Hz per thruster.\n")
    print(table(vessels, extra))
    print()
    print(limits(vessels, a.max_load))
    return 0


if __name__ == "__main__":
    sys.exit(main())
