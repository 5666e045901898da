"""The checks of the CAN hardware-in-the-loop stage (tests/hil/run_all), on the files the runs
wrote: one line per check ("PASS name: figures" / "FAIL name: why"), exit 1 when one fails.

usage: check_hil.py OUT_DIR DBC [--tol FRAC] [--ref-prefix-s S]
OUT_DIR holds tanker/ (tools/hil, tanker Env-I), lcm/ (tools/sim, the same scenario over LCM
only), faults/ (tools/hil, tests/hil/tanker_env1_faults.toml with frames injected and the
controller killed) and optionally extra_*/ (scripts run inside the VM: extra.json), among them
extra_direct_fd/ (tools/hil --where direct --can-fd run inside the VM guest: its run/ folder).

Independent of the code under test: frames are decoded with cantools from the DBC (loaded
strict), the CRC-8/SAE-J1850 and the counter rule are computed here, the commands come from
the controller's HF_CMD in lcm.log (generated LCM Python types), the physical bounds of the
watchdog check from the vessel file's shaft rate and thrust lag.
"""
import argparse
import csv
import glob
import json
import math
import os
import re
import sys

import cantools

RESULTS = []


sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "can"))
from e2e_ref import frame_crc  # noqa: E402


def result(ok, name, text):
    RESULTS.append(ok)
    print(f"{'PASS' if ok else 'FAIL'} {name}: {text}", flush=True)


def load_json(path):
    with open(path) as f:
        return json.load(f)


CANDUMP_LINE = re.compile(r"\((\d+\.\d+)\) \S+ ([0-9A-Fa-f]+)#(#[0-9A-Fa-f])?([0-9A-Fa-f]*)\s*$")


def read_candump(path, flags=None):
    """[(t_wall_s, id, bytes)] in bus order. flags (a list): gets per frame None for a classic
    frame, the CAN FD flags (candump -L "ID##F...": F = FDF | BRS | ESI bits) for an FD one."""
    out = []
    with open(path) as f:
        for line in f:
            m = CANDUMP_LINE.match(line)
            if m:
                out.append((float(m.group(1)), int(m.group(2), 16), bytes.fromhex(m.group(4))))
                if flags is not None:
                    flags.append(int(m.group(3)[1], 16) if m.group(3) else None)
    return out


def read_truth(path):
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        rows = [list(map(float, row)) for row in r]
    return head, rows


def load_cmds(lcm_path):
    """The HF_CMD messages of lcm.log in log order (controller's and, after a kill, the
    barrier keeper's)."""
    import lcm
    import holdfast
    out = []
    for ev in lcm.EventLog(lcm_path, "r"):
        if ev.channel == "HF_CMD":
            out.append(holdfast.thruster_command_t.decode(ev.data))
    return out


def load_status(lcm_path):
    import lcm
    import holdfast
    out = []
    for ev in lcm.EventLog(lcm_path, "r"):
        if ev.channel == "HF_STATUS":
            m = holdfast.controller_status_t.decode(ev.data)
            out.append((m.meas_sim_time_us / 1e6, m.available_mask, m.seq))
    return out


# ---- 1. station keeping over CAN against LCM only --------------------------------------------
def check_stats(out, tol):
    try:
        a = load_json(os.path.join(out, "lcm/summary.json"))
        b = load_json(os.path.join(out, "tanker/summary.json"))
        sa, sb = a["statistics"], b["statistics"]
        rows, bad = [], 0
        for name, x, y in (("BLS distance mean", sa["bls_distance_m"]["mean"], sb["bls_distance_m"]["mean"]),
                           ("BLS distance std", sa["bls_distance_m"]["std"], sb["bls_distance_m"]["std"]),
                           ("BLS distance max", sa["bls_distance_m"]["max"], sb["bls_distance_m"]["max"]),
                           ("BLS radius", sa["bls_radius_m"], sb["bls_radius_m"])):
            rel = abs(x - y) / max(abs(x), 1e-9)
            bad += rel > tol
            rows.append(f"{name} {x:.3f}/{y:.3f} m ({100 * rel:.2f} %)")
        span = f"{sb['t_first_s']:.0f}..{sb['t_last_s']:.0f} s of {b.get('sim_s')} s"
        lock = b.get("lockstep_on_time")
        result(bad == 0 and lock and b["plant"].get("exit_code") == 0,
               "station keeping over CAN within 5 % of LCM only (tanker Env-I)",
               f"LCM/CAN {'; '.join(rows)}; window {span}; lockstep on time {lock}")
    except (OSError, KeyError, ValueError, TypeError) as e:
        result(False, "station keeping over CAN within 5 % of LCM only (tanker Env-I)",
               f"{type(e).__name__}: {e}")


# ---- 2. every frame against the DBC, the CRC, the counter and the published commands ----------
def e2e_errors(frames, skip=()):
    """Frames whose CRC is wrong, identifiers whose Counter does not step +1 mod 16."""
    bad_crc, bad_ctr, last = [], [], {}
    for j, (_t, i, d) in enumerate(frames):
        if j in skip or len(d) != 8:
            continue
        if frame_crc(i, d) != d[7]:
            bad_crc.append(j)
        c = d[6] >> 4
        if i in last and c != (last[i] + 1) % 16:
            bad_ctr.append(j)
        last[i] = c
    return bad_crc, bad_ctr


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def check_frames(out, db, run="tanker", name=None, fd=False):
    """The run's candump.log against its HF_CMD and the DBC (fd: every frame a CAN FD frame with
    bit-rate switch, decoded with the FD DBC)."""
    name = name or "candump.log decoded with cantools matches the HF_CMD commands frame for frame, every CRC and Counter right"
    flags = []
    try:
        frames = read_candump(os.path.join(out, run, "candump.log"), flags)
        summ = load_json(os.path.join(out, run, "summary.json"))
        n = len(summ["can"]["plant"]["drives"])
        cmds = load_cmds(os.path.join(out, run, "lcm.log"))
    except (OSError, KeyError, ValueError, TypeError) as e:
        result(False, name, f"{type(e).__name__}: {e}")
        return False
    msgs = {m.frame_id: m for m in db.messages}
    undecodable = 0
    per_id = {}
    for _t, i, d in frames:
        if i not in msgs:
            undecodable += 1
            continue
        try:
            raw = msgs[i].decode(d, decode_choices=False, scaling=False)
            phys = msgs[i].decode(d, decode_choices=False)
        except Exception:  # noqa: BLE001 - cantools raises several kinds
            undecodable += 1
            continue
        if 0x100 <= i < 0x110:
            per_id.setdefault(i - 0x100, []).append((raw, phys))
    bad_crc, bad_ctr = e2e_errors(frames)
    mism, why = 0, ""
    counts = [len(per_id.get(k, [])) for k in range(n)]
    if any(c != len(cmds) for c in counts):
        mism += 1
        why = f"ThrCmd frames per drive {counts} vs {len(cmds)} HF_CMD"
    for k, m in enumerate(cmds):
        for i in range(n):
            if k >= len(per_id.get(i, [])):
                break
            raw, phys = per_id[i][k]
            en = (m.enabled_mask >> i) & 1
            ok = raw["Enable"] == en and raw["CtrlMode"] == m.mode
            if math.isfinite(m.rpm[i]):
                ok &= raw["SpMode"] == 1 and abs(phys["SpeedSp"] - m.rpm[i]) <= 0.001 + 1e-6 * abs(m.rpm[i])
            elif math.isfinite(m.thrust_N[i]):
                ok &= raw["SpMode"] == 0 and abs(phys["ThrustSp"] - m.thrust_N[i]) <= 0.25 + 1e-6 * abs(m.thrust_N[i])
            else:
                ok &= raw.get("ThrustSp", raw.get("SpeedSp")) == 0xFFFFFF
            if math.isnan(m.angle_rad[i]):
                ok &= raw["AngleSp"] == 0xFFFF
            else:
                ok &= abs(wrap(phys["AngleSp"] - m.angle_rad[i])) <= 0.0001 + 1e-6
            if not ok:
                mism += 1
                if not why:
                    why = (f"HF_CMD seq {m.seq} thruster {i}: thrust {m.thrust_N[i]:.3f} N rpm "
                           f"{m.rpm[i]:.4f} angle {m.angle_rad[i]:.5f} enabled {en} mode {m.mode} vs frame {phys}")
    kinds = summ["can"]["bus"]["by_kind"]
    text = (f"{len(frames)} frames ({', '.join(f'{k} {v}' for k, v in kinds.items())}), "
            f"{len(cmds)} HF_CMD x {n} thrusters compared, mismatches {mism}, undecodable "
            f"{undecodable}, bad CRC {len(bad_crc)}, counter breaks {len(bad_ctr)}")
    ok_fmt = True
    if fd:
        n_fd = sum(1 for f in flags if f is not None)
        n_brs = sum(1 for f in flags if f is not None and f & 1)
        ok_fmt = n_fd == len(frames) and n_brs == len(frames) and all(m.is_fd for m in db.messages)
        text += f"; CAN FD frames {n_fd} of {len(frames)}, with BRS {n_brs}, DBC messages all FD"
    else:
        ok_fmt = all(f is None for f in flags)
    text += " (tolerance one wire step: 0.001 rpm, 0.25 N, 1e-4 rad; the codec computes in float)"
    ok = (mism == 0 and undecodable == 0 and not bad_crc and not bad_ctr and len(cmds) > 0
          and ok_fmt)
    result(ok, name, text + (f"; first: {why}" if why else ""))
    return ok


# ---- zero heap in the loop with --can (hf-controller-heapcount) --------------------------------
HEAP_LINE = re.compile(r"heap calls\s+(\d+) in (\d+) steady-state ticks \((window (?:in)?complete); "
                       r"ticks (\d+)\.\.(\d+)\); (\d+) since start")


def heap_figures(path):
    """(calls in the window, ticks, complete, first tick, last tick, calls since start) from
    hf-controller-heapcount's summary, None when the line is missing."""
    with open(path) as f:
        m = HEAP_LINE.search(f.read())
    if not m:
        return None
    return (int(m.group(1)), int(m.group(2)), m.group(3) == "window complete", int(m.group(4)),
            int(m.group(5)), int(m.group(6)))


def check_heap(out, run="tanker", what="--can vcan0, tanker Env-I"):
    name = f"zero heap calls per tick in the controller's loop with {what} (hf-controller-heapcount)"
    try:
        h = heap_figures(os.path.join(out, run, "controller.out"))
        if h is None:
            result(False, name, f"no heap line in {run}/controller.out (hf-controller-heapcount "
                   "not built, or the run failed)")
            return
        n, ticks, complete, t0, t1, total = h
        result(n == 0 and complete and ticks >= 100 and total > 100, name,
               f"{n} heap calls in {ticks} ticks ({t0}..{t1}, after the start-up), "
               f"{n / max(ticks, 1):.3g} per tick; {total} calls since start (LCM, glib, the CAN "
               f"sockets' set-up)")
    except (OSError, ValueError) as e:
        result(False, name, f"{type(e).__name__}: {e}")


# ---- tools/hil's direct path (no VM) with CAN FD, run inside the VM guest -------------------
def check_direct_fd(out, dbc_fd):
    d = os.path.join(out, "extra_direct_fd")
    if not os.path.isdir(d):
        return
    sub = "extra_direct_fd/run"
    try:
        outer = load_json(os.path.join(out, "hil-where.json")).get("where")
    except (OSError, ValueError):
        outer = None
    name = ("tools/hil --where direct (unshare -n, its own vcan0) ran " +
            ("inside the VM guest" if outer == "vm" else f"in the batch ({outer})") + ", CAN FD")
    try:
        summ = load_json(os.path.join(out, sub, "summary.json"))
        can = summ["can"]
        sock = can["plant"]["socket"]
        ctl = can["controller"].get("rx", {})
        where = summ["hil"]["where"]
        ok = (where == "direct" and can.get("fd") is True and can.get("mtu") == 72 and
              summ["plant"].get("exit_code") == 0 and summ.get("lockstep_on_time") and
              sock["rx_frames"] > 0 and sock["rx_fd"] == sock["rx_frames"] and
              ctl.get("FD", -1) == ctl.get("frames", -2) > 0)
        result(ok, name,
               f"where {where}, vcan0 MTU {can.get('mtu')}, {summ.get('sim_s')} s simulated, "
               f"plant exit {summ['plant'].get('exit_code')}, lockstep on time "
               f"{summ.get('lockstep_on_time')}; drives received {sock['rx_frames']} frames "
               f"({sock['rx_fd']} FD), controller received {ctl.get('frames')} ({ctl.get('FD')} FD)"
               f"; BLS distance mean {summ['statistics']['bls_distance_m']['mean']:.3f} m")
    except (OSError, KeyError, ValueError, TypeError) as e:
        result(False, name, f"{type(e).__name__}: {e}")
    db = cantools.database.load_file(dbc_fd, strict=True)
    check_frames(out, db, run=sub, fd=True,
                 name="CAN FD: candump.log of the direct run decoded with cantools (holdfast_fd.dbc "
                 "strict) matches HF_CMD frame for frame, every CRC and Counter right")
    check_heap(out, run=sub, what="--can vcan0 --can-fd, the direct run")


# ---- 3..5 on the faults run --------------------------------------------------------------------
def check_faults(out, db):
    d = os.path.join(out, "faults")
    try:
        summ = load_json(os.path.join(d, "summary.json"))
        can = summ["can"]
        drives = can["plant"]["drives"]
        frames = read_candump(os.path.join(d, "candump.log"))
        head, rows = read_truth(os.path.join(d, "truth.csv"))
        vessel = summ["vessel_file"]
        import tomllib
        with open(os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(
                os.path.abspath(__file__)))), vessel), "rb") as f:
            thr = tomllib.load(f)["thruster"]
        period = 0.5
    except (OSError, KeyError, ValueError, TypeError) as e:
        for nm in ("corrupted and replayed frames", "watchdog", "silent drive"):
            result(False, nm, f"the faults run has no results: {type(e).__name__}: {e}")
        return
    n = len(drives)
    col = {h: j for j, h in enumerate(head)}
    t = [r[0] for r in rows]

    # 3. corrupted + replayed frame
    nm = "a corrupted (cansend, wrong CRC) and a replayed frame refused and counted, the drive keeps the last valid command"
    inj = can.get("injected", [])
    try:
        idx = inj[0]["thruster"] if inj else None
        dr = drives[idx] if idx is not None else {}
        rr = dr.get("refused_by_reason", {})
        kinds = sorted(x["kind"] for x in inj)
        others = sum(x["refused"] for x in drives if x["index"] != idx)
        on_bus = [j for j, (_t, i, dd) in enumerate(frames)
                  for x in inj if i == x["id"] and dd.hex().upper() == x["data"]]
        # the replayed frame appears twice (genuine + replay), the corrupted one once
        crc_of_corrupt = [frame_crc(x["id"], bytes.fromhex(x["data"]))
                          == bytes.fromhex(x["data"])[7] for x in inj if x["kind"] == "corrupt"]
        # the drive's command unchanged: the run equals the uninjected tanker run until the
        # drive silence at 60 s (same scenario, same seed; lockstep is deterministic)
        href, rref = read_truth(os.path.join(out, "tanker/truth.csv"))
        upto = 60.0
        same = href == head
        # the drive reports BAD_COMMAND (16) after a refused frame: the faults columns are
        # compared without that bit, and the bit is counted
        fcols = {j for j, h in enumerate(head) if h.endswith("_faults")}
        ndiff, first, bad_cmd_rows = 0, None, 0
        cmp_rows = 0
        for a, b in zip(rref, rows):
            if a[0] >= upto - 1e-9:
                break
            cmp_rows += 1
            if any(int(b[j]) & 16 for j in fcols):
                bad_cmd_rows += 1
            am = [int(x) & ~16 if j in fcols else x for j, x in enumerate(a)]
            bm = [int(x) & ~16 if j in fcols else x for j, x in enumerate(b)]
            if am != bm:
                ndiff += 1
                first = first if first is not None else a[0]
        ok = (kinds == ["corrupt", "replay"] and rr.get("crc") == 1 and
              rr.get("repeat", 0) + rr.get("sequence", 0) == 1 and dr.get("refused") == 2 and
              others == 0 and crc_of_corrupt == [False] and len(on_bus) == 3 and same and
              ndiff == 0 and cmp_rows >= int(upto / period) - 1)
        result(ok, nm, f"drive {idx} ({dr.get('name')}): injected {kinds} after ticks "
               f"{[x['after_tick'] for x in inj]}, refused {dr.get('refused')} (crc {rr.get('crc')}, "
               f"repeat {rr.get('repeat')}, sequence {rr.get('sequence')}), other drives refused "
               f"{others}; truth identical to the uninjected run for {cmp_rows} rows "
               f"(t < {upto:.0f} s, fault bits without BAD_COMMAND): {ndiff == 0 and same}; BAD_COMMAND "
               f"reported in {bad_cmd_rows} rows"
               + (f" (first difference at {first} s)" if first is not None else ""))
    except (KeyError, IndexError, TypeError, OSError, ValueError) as e:
        result(False, nm, f"{type(e).__name__}: {e}")

    # 4. watchdog after SIGKILL
    nm = "controller killed (SIGKILL): every drive's set point to zero within the watchdog time, thrust to zero"
    try:
        killed = can["controller_killed"]
        wd = can["plant"]["watchdog_s"]
        ramp = can["plant"]["ramp_time_s"]
        inj_ids = {x["id"] for x in inj}
        lines, bad = [], 0
        for i in range(n):
            cid = 0x100 + i
            nf = sum(1 for _t, ii, _d in frames if ii == cid) - sum(1 for x in inj if x["id"] == cid)
            t_last = (nf - 1) * period  # frame k answers measurement k (k * period)
            # the controller's all-stop never came (SIGKILL): the last frame is before the kill
            if t_last > killed["at_sim_s"] + 1e-9:
                bad += 1
                lines.append(f"{i}: frames after the kill")
                continue
            fl = col[f"thr{i}_faults"]
            tn = next((r[0] for r in rows if r[0] > t_last and int(r[fl]) & 32), None)
            rpm_last = abs(next(r[col[f"thr{i}_rpm"]] for r in rows if r[0] >= t_last))
            rate = float(thr[i]["speed_rate_rpm_s"])
            tau = float(thr[i]["time_const_s"])
            rating = max(float(thr[i]["max_thrust_fwd_N"]), float(thr[i]["max_thrust_rev_N"]))
            t_zero_sp = t_last + wd + ramp
            bound = t_zero_sp + rpm_last / rate + tau * math.log(100.0) + period
            tcol = col[f"thr{i}_thrust_N"]
            below = next((r[0] for r in rows if r[0] >= t_last and abs(r[tcol]) <= 0.01 * rating
                          and all(abs(q[tcol]) <= 0.01 * rating for q in rows if q[0] >= r[0])), None)
            # after the set point is zero the thrust magnitude never grows
            after = [abs(r[tcol]) for r in rows if r[0] >= t_zero_sp]
            grows = any(b > a + 1e-3 * rating for a, b in zip(after, after[1:]))
            ok_i = (tn is not None and tn - t_last <= wd + period + 1e-9 and below is not None
                    and below <= bound + 1e-9 and not grows)
            bad += not ok_i
            lines.append(f"{i}: NO_COMMAND {'-' if tn is None else f'{tn - t_last:.1f}'} s after its last "
                         f"command, thrust < 1 % at {'never' if below is None else f'{below - t_last:.1f}'} s "
                         f"(bound {bound - t_last:.1f} s)")
        result(bad == 0 and t[-1] >= killed["at_sim_s"] + 30, nm,
               f"killed at {killed['at_sim_s']:.1f} s, watchdog {wd} s, ramp {ramp} s, run to "
               f"{t[-1]:.0f} s; " + "; ".join(lines))
    except (KeyError, IndexError, TypeError, StopIteration, ValueError) as e:
        result(False, nm, f"{type(e).__name__}: {e}")

    # 5. silent drive re-allocated
    nm = "a drive that stops answering (No.1, feedback_lost at 60 s) is allocated away by the controller"
    try:
        st = load_status(os.path.join(d, "lcm.log"))
        cmds = load_cmds(os.path.join(d, "lcm.log"))
        t_fail, kill_t = 60.0, killed["at_sim_s"]
        cc = can["controller"]
        timeout_s = 0.5
        m = re.search(r"drive timeout (\d+) ms", " ".join(cc.get("lines", [])))
        if m:
            timeout_s = int(m.group(1)) / 1000.0
        out_at = next((ts for ts, mask, _s in st if ts >= t_fail and not (mask & 1)), None)
        back = any(mask & 1 for ts, mask, _s in st if out_at is not None and out_at <= ts < kill_t)
        before = all(mask & 1 for ts, mask, _s in st if ts < t_fail)
        zero = all(abs(c.thrust_N[0]) < 1e-6 or not (c.enabled_mask & 1)
                   for c in cmds if out_at is not None and out_at <= c.meas_sim_time_us / 1e6 < kill_t
                   and c.enabled_mask != 0)
        # the controller was killed at the end of this run: it printed no summary (no count)
        timeouts = cc.get("link", {}).get("drive_timeouts")
        fb0 = drives[0].get("feedback_sent")
        ok = (out_at is not None and out_at - t_fail <= timeout_s + 2 * period + 1e-9 and not back
              and before and zero and (timeouts is None or timeouts >= 1) and fb0 is not None
              and fb0 <= int(t_fail / period) + 2)
        result(ok, nm, f"available in every status before 60 s: {before}; out of the allocation at "
               f"{out_at} s ({'-' if out_at is None else f'{out_at - t_fail:.1f}'} s after, drive timeout "
               f"{timeout_s} s), back before the kill: {back}; its commands zero: {zero}; controller "
               f"drive timeouts {'- (killed: no summary)' if timeouts is None else timeouts}; "
               f"drive 0 feedback frames {fb0} (none after 60 s: {fb0 is not None and fb0 <= int(t_fail / period) + 2})")
    except (KeyError, IndexError, TypeError, ValueError, OSError) as e:
        result(False, nm, f"{type(e).__name__}: {e}")


def check_extras(out):
    for p in sorted(glob.glob(os.path.join(out, "extra_*", "extra.json"))):
        name = os.path.basename(os.path.dirname(p))[6:]
        try:
            e = load_json(p)
            with open(os.path.join(os.path.dirname(p), "extra.out")) as f:
                tail = [ln for ln in f.read().splitlines() if ln.strip()][-1:]
            result(e["rc"] == 0, f"{name} on vcan (in the same boot)",
                   f"exit {e['rc']} after {e['wall_s']:.1f} s; {tail[0] if tail else ''}")
        except (OSError, KeyError, ValueError) as ex:
            result(False, name, f"{type(ex).__name__}: {ex}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("dbc")
    ap.add_argument("--tol", type=float, default=0.05)
    a = ap.parse_args()
    db = cantools.database.load_file(a.dbc, strict=True)
    check_stats(a.out, a.tol)
    check_frames(a.out, db)
    check_heap(a.out)
    check_faults(a.out, db)
    check_extras(a.out)
    check_direct_fd(a.out, os.path.join(os.path.dirname(os.path.abspath(a.dbc)), "holdfast_fd.dbc"))
    return 0 if RESULTS and all(RESULTS) else 1


if __name__ == "__main__":
    sys.exit(main())
