"""Station-keeping and track-keeping statistics of a holdfast run, defined once here and in
docs/statistics.md (the report, tools/sim and tests/sim all use these functions).

Inputs are the plant's ground truth (hf-plant --csv, docs/scenarios.md "CSV columns"): the
low-frequency pose of the hull origin (x_m, y_m, psi_rad), the control point (cp_x_m, cp_y_m;
the tanker's bow loading system, BLS) and the depth z_m, one row per measurement instant.
Angles are radians inside, degrees only in the returned *_deg figures.
"""
import math
import random

import numpy as np


# ---- geometry -------------------------------------------------------------------------------
def wrap_pi(a):
    """Angle(s) wrapped to [-pi, pi)."""
    return (np.asarray(a, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi


def to_setpoint_frame(d_north_m, d_east_m, heading_rad):
    """Offset (north, east) rotated into the set-heading frame: returns (surge, sway), surge
    along the set heading, sway to its starboard. heading_rad is compass (0 = north, clockwise),
    so surge = dn cos psi + de sin psi, sway = -dn sin psi + de cos psi (R(psi)^T applied)."""
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    dn = np.asarray(d_north_m, dtype=float)
    de = np.asarray(d_east_m, dtype=float)
    return c * dn + s * de, -s * dn + c * de


def _circle2(a, b):
    cx, cy = (a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0
    return cx, cy, math.hypot(a[0] - cx, a[1] - cy)


def _circle3(a, b, c):
    """Circumcircle of a, b, c; None when they are (nearly) collinear."""
    ax, ay = a
    bx, by = b[0] - ax, b[1] - ay
    cx, cy = c[0] - ax, c[1] - ay
    d = 2.0 * (bx * cy - by * cx)
    scale = max(bx * bx + by * by, cx * cx + cy * cy)
    if scale == 0.0 or abs(d) <= 1e-14 * scale:
        return None
    b2, c2 = bx * bx + by * by, cx * cx + cy * cy
    ux = (cy * b2 - by * c2) / d
    uy = (bx * c2 - cx * b2) / d
    return ax + ux, ay + uy, math.hypot(ux, uy)


def _inside(circ, p, tol):
    return math.hypot(p[0] - circ[0], p[1] - circ[1]) <= circ[2] + tol


def min_enclosing_circle(points, rng_seed=0):
    """Minimal enclosing circle of 2-D points (Welzl's algorithm, randomised incremental form,
    expected O(n)). points: array-like (n, 2), n >= 1, finite. Returns (cx, cy, r).
    The input is deduplicated and shuffled with a fixed seed, so the result is reproducible."""
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) == 0:
        raise ValueError("min_enclosing_circle: need an (n, 2) array with n >= 1")
    if not np.all(np.isfinite(pts)):
        raise ValueError("min_enclosing_circle: points must be finite")
    pts = np.unique(pts, axis=0)
    p = [tuple(v) for v in pts.tolist()]
    random.Random(rng_seed).shuffle(p)
    span = float(np.max(np.abs(pts))) if len(pts) else 0.0
    tol = 1e-12 * max(1.0, span)
    circ = (p[0][0], p[0][1], 0.0)
    for i in range(1, len(p)):
        if _inside(circ, p[i], tol):
            continue
        # p[i] is on the boundary of the MEC of p[0..i]
        circ = (p[i][0], p[i][1], 0.0)
        for j in range(i):
            if _inside(circ, p[j], tol):
                continue
            # p[i], p[j] both on the boundary
            circ = _circle2(p[i], p[j])
            for k in range(j):
                if _inside(circ, p[k], tol):
                    continue
                c3 = _circle3(p[i], p[j], p[k])
                if c3 is None:  # collinear: the widest pair spans them
                    c3 = max((_circle2(p[i], p[j]), _circle2(p[i], p[k]), _circle2(p[j], p[k])),
                             key=lambda c: c[2])
                circ = c3
    return circ


# ---- summaries ------------------------------------------------------------------------------
def summary(x):
    """mean, std (population, ddof 0), min, max and max |x| of a 1-D array (NaN-free)."""
    x = np.asarray(x, dtype=float)
    if len(x) == 0:
        nan = float("nan")
        return {"mean": nan, "std": nan, "min": nan, "max": nan, "max_abs": nan}
    return {"mean": float(np.mean(x)), "std": float(np.std(x)), "min": float(np.min(x)),
            "max": float(np.max(x)), "max_abs": float(np.max(np.abs(x)))}


def window_mask(t_s, warmup_s, window_s):
    """Samples with warmup_s <= t < warmup_s + window_s (the whole rest if window_s is None)."""
    t = np.asarray(t_s, dtype=float)
    m = t >= warmup_s - 1e-9
    if window_s is not None:
        m &= t < warmup_s + window_s - 1e-9
    return m


def load_truth(path):
    """The ground-truth CSV as a dict of numpy arrays, one per column."""
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[0] == 0:
        raise ValueError(f"{path}: no rows")
    return {name: data[:, i] for i, name in enumerate(header)}


# ---- station keeping (DP) -------------------------------------------------------------------
def dp_statistics(truth, setpoint_ned_m, setpoint_heading_rad, warmup_s, window_s,
                  watch_circle_m=50.0):
    """Statistics of a DP run over the window [warmup_s, warmup_s + window_s) of the truth.

    setpoint_ned_m: target of the control point (north, east), m; setpoint_heading_rad compass.
    The hull origin's set point is the control-point target minus R(psi_sp) cp_body, i.e. where
    the origin is when the control point is on target at the set heading; cp_body is recovered
    from the truth itself (cp - origin rotated back by psi), so no vessel file is needed.
    Returns a dict (docs/statistics.md lists the keys)."""
    t = truth["t_s"]
    m = window_mask(t, warmup_s, window_s)
    n = int(np.count_nonzero(m))
    out = {"warmup_s": float(warmup_s), "window_s": None if window_s is None else float(window_s),
           "samples": n, "t_first_s": float(t[m][0]) if n else None,
           "t_last_s": float(t[m][-1]) if n else None, "watch_circle_m": watch_circle_m}
    if n == 0:
        out["error"] = "no samples in the statistics window"
        return out
    sn, se = setpoint_ned_m
    psi_sp = setpoint_heading_rad
    x, y, psi = truth["x_m"][m], truth["y_m"][m], truth["psi_rad"][m]
    cpx, cpy = truth["cp_x_m"][m], truth["cp_y_m"][m]
    # control point in the body frame (constant; median over the window against round-off)
    dn, de = cpx - x, cpy - y
    c, s = np.cos(psi), np.sin(psi)
    body_x = float(np.median(c * dn + s * de))
    body_y = float(np.median(-s * dn + c * de))
    on, oe = sn - (math.cos(psi_sp) * body_x - math.sin(psi_sp) * body_y), \
        se - (math.sin(psi_sp) * body_x + math.cos(psi_sp) * body_y)
    cs, cw = to_setpoint_frame(cpx - sn, cpy - se, psi_sp)
    hs, hw = to_setpoint_frame(x - on, y - oe, psi_sp)
    yaw_deg = np.degrees(wrap_pi(psi - psi_sp))
    dist = np.hypot(cpx - sn, cpy - se)
    mcx, mcy, mr = min_enclosing_circle(np.column_stack([cpx, cpy]))
    out.update({
        "control_point_body_m": [body_x, body_y],
        "cp_surge_m": summary(cs), "cp_sway_m": summary(cw),
        "origin_surge_m": summary(hs), "origin_sway_m": summary(hw),
        "yaw_deg": summary(yaw_deg),
        "bls_distance_m": summary(dist),
        "bls_radius_m": mr, "bls_circle_centre_ned_m": [mcx, mcy],
        "bls_max_distance_m": float(np.max(dist)),
        "inside_watch_circle": bool(np.max(dist) <= watch_circle_m),
    })
    return out


# ---- track keeping (ROV) --------------------------------------------------------------------
def cross_track_m(north_m, east_m, a, b):
    """Signed cross-track error from the line a -> b (north, east), positive to the starboard
    (right) of the direction of travel."""
    dn, de = b[0] - a[0], b[1] - a[1]
    L = math.hypot(dn, de)
    if L == 0.0:
        raise ValueError("cross_track_m: leg of zero length")
    pn = np.asarray(north_m, dtype=float) - a[0]
    pe = np.asarray(east_m, dtype=float) - a[1]
    return (dn * pe - de * pn) / L


def track_statistics(truth, waypoints, accept_radius_m, depth_m=None):
    """Statistics of a track run. waypoints: [(north, east, heading_rad), ...] (>= 2).
    Leg k runs from waypoint k to k+1. Waypoint k+1 is reached at the first instant, after
    waypoint k was reached (waypoint 0 at t = 0), at which the control point is within
    accept_radius_m of it; leg k's samples are those from reaching waypoint k to reaching k+1.
    The track is completed when the last waypoint is reached."""
    t = truth["t_s"]
    px, py = truth["cp_x_m"], truth["cp_y_m"]
    psi = truth["psi_rad"]
    nleg = len(waypoints) - 1
    if nleg < 1:
        raise ValueError("track_statistics: need at least 2 waypoints")
    legs = []
    k0 = 0  # index where the current leg started
    reached_all = True
    for k in range(nleg):
        a, b = waypoints[k], waypoints[k + 1]
        d = np.hypot(px[k0:] - b[0], py[k0:] - b[1])
        hit = np.nonzero(d <= accept_radius_m)[0]
        end = k0 + int(hit[0]) if len(hit) else len(t) - 1
        sl = slice(k0, end + 1)
        xte = cross_track_m(px[sl], py[sl], a, b)
        hdg = np.degrees(wrap_pi(psi[sl] - b[2]))
        legs.append({
            "leg": k, "from": [a[0], a[1]], "to": [b[0], b[1]],
            "completed": bool(len(hit)), "t_start_s": float(t[k0]),
            "t_end_s": float(t[end]) if len(hit) else None,
            "samples": end - k0 + 1,
            "xte_rms_m": float(np.sqrt(np.mean(xte ** 2))),
            "xte_max_m": float(np.max(np.abs(xte))),
            "heading_err_rms_deg": float(np.sqrt(np.mean(hdg ** 2))),
        })
        if not len(hit):
            reached_all = False
            break
        k0 = end
    done_t = legs[-1]["t_end_s"] if reached_all else None
    # all samples on any leg (the end sample of a leg is the start of the next: counted once)
    last = int(np.searchsorted(t, done_t, side="right")) if reached_all else len(t)
    xte_all = []
    for lg in legs:
        i0 = int(np.searchsorted(t, lg["t_start_s"]))
        i1 = int(np.searchsorted(t, lg["t_end_s"])) if lg["t_end_s"] is not None else len(t) - 1
        if lg is not legs[-1]:
            i1 -= 1
        a, b = waypoints[lg["leg"]], waypoints[lg["leg"] + 1]
        xte_all.append(cross_track_m(px[i0:i1 + 1], py[i0:i1 + 1], a, b))
    xte_all = np.concatenate(xte_all) if xte_all else np.zeros(0)
    out = {"completed": reached_all, "time_to_complete_s": done_t,
           "legs_completed": sum(1 for lg in legs if lg["completed"]), "legs_total": nleg,
           "accept_radius_m": accept_radius_m, "legs": legs,
           "xte_rms_m": float(np.sqrt(np.mean(xte_all ** 2))) if len(xte_all) else None,
           "xte_max_m": float(np.max(np.abs(xte_all))) if len(xte_all) else None}
    if depth_m is not None and "z_m" in truth:
        dz = truth["z_m"][:last] - depth_m
        out["depth_m"] = float(depth_m)
        out["depth_err_m"] = summary(dz)
        out["depth_err_m"]["rms"] = float(np.sqrt(np.mean(dz ** 2)))
    return out
