#!/usr/bin/env python3
"""Derive the controller's linear damping ([vessel] damp_lin) from the plant's hull models.

usage: tools/derive_damping.py VESSEL.toml SCENARIO.toml [SCENARIO.toml ...] [--speed U]

The plant (plant_sim, docs/plant-model.md) has a small linear D(0) and quadratic loads on the
velocity relative to the water: the tanker's current coefficients (eq. 7-11) and wind (eq. 12),
the ROV's per-axis quadratic damping. The controller's estimator and feed-forward model the hull
as M nu' = -D nu + R^T b + tau with a constant diagonal D (docs/ekf.md). The D that predicts the
motion between position fixes is the slope of the hull loads with respect to the body velocity
at the operating point, -d tau_hull / d nu; the rest of the load is the bias b.

Operating points, from the scenario files (their [environment.current], [environment.wind],
set point or waypoints): DP = at rest at the set heading; track = each leg flown forward at the
track speed ([track] speed_m_s, or --speed) at the leg's heading, and for yaw also the turn to
each leg's heading at half the vessel's [guidance] max_yaw_rate_deg_s. The slope is a central
difference of the load written here from the [plant.*] tables of the vessel file (the same
equations as plant_sim/model/src/hull.cpp, re-implemented: this tool reads the tables, it
does not call the plant). Printed: the slope per operating point and their mean, the line to
put in the vessel file. Only the diagonal is used (the estimator has no cross terms).
--eig (DP scenarios of the tanker): the eigenvalues of the linearised closed loop with the
vessel file's [control] PD gains at the control point (docs/control.md).
"""
import argparse
import math
import os
import sys
import tomllib

import numpy as np


def load(path):
    with open(path, "rb") as f:
        return tomllib.load(f)


def table(tab, g):
    """Coefficients at angle g (rad) of a 0..180 deg table; port side by symmetry (cx even,
    cy and cn odd), linear interpolation, as the plant's CoeffTable::eval."""
    a = math.remainder(g, 2.0 * math.pi)
    s = 1.0
    if a < 0.0:
        a, s = -a, -1.0
    ang = np.radians(tab["angle_deg"])
    return (float(np.interp(a, ang, tab["cx"])), s * float(np.interp(a, ang, tab["cy"])),
            s * float(np.interp(a, ang, tab["cn"])))


def flow_body(speed, from_deg, psi):
    """Body-frame velocity of a flow coming FROM from_deg (compass) at heading psi."""
    beta = math.radians(from_deg) + math.pi
    return speed * math.cos(beta - psi), speed * math.sin(beta - psi)


def crossflow(v, r, L, n=4000):
    """eq. 10-11 integrands int [(v + x r)|v + x r| - v|v|] (1, x) dx over the hull (midpoint)."""
    x = (np.arange(n) + 0.5) / n * L - 0.5 * L
    s = v + x * r
    f = s * np.abs(s) - v * abs(v)
    dx = L / n
    return float(np.sum(f) * dx), float(np.sum(x * f) * dx)


def tanker_load(vf, nu, psi, env):
    """Hull loads that depend on the velocity (surge N, sway N, yaw N m): current eq. 7-11,
    wind eq. 12, C_RB and C_A (eq. 4-5), D(0) on the relative velocity."""
    p = vf["plant"]
    h, vs = p["hull"], vf["vessel"]
    rho, rho_a = p["rho_water_kg_m3"], p.get("rho_air_kg_m3", 1.226)
    L, B, T = vs["length_m"], vs["beam_m"], vs["draft_m"]
    u, v, r = nu
    uc, vc = flow_body(env["cur_speed"], env["cur_from"], psi)
    ur, vr = u - uc, v - vc
    m = h["mass_kg"]
    cx, cy, cn = table(p["current"], math.atan2(vr, ur)) if ur or vr else (0.0, 0.0, 0.0)
    q = 0.5 * rho * (ur * ur + vr * vr)
    i2, i6 = crossflow(vr, r, L)
    kcf = 0.5 * rho * T * p["current"]["cy_crossflow"]
    f = np.array([-q * B * T * cx, -q * L * T * cy - kcf * i2, -q * L * L * T * cn - kcf * i6])
    if env["wind_speed"] > 0.0:
        uw, vw = flow_body(env["wind_speed"], env["wind_from"], psi)
        wx, wy, wn = table(p["wind"], math.atan2(v - vw, u - uw))
        qa = 0.5 * rho_a * ((u - uw) ** 2 + (v - vw) ** 2)
        f += [-qa * p["wind"]["af_m2"] * wx, -qa * p["wind"]["as_m2"] * wy,
              -qa * p["wind"]["as_m2"] * L * wn]
    a13 = h["y_vdot"] * vr + h["y_rdot"] * r
    crb = [-m * v * r, m * u * r, 0.0]
    ca = [a13 * r, -h["x_udot"] * ur * r, -a13 * ur + h["x_udot"] * ur * vr]
    d0 = [-h["x_u"] * ur, -h["y_v"] * vr - h["y_r"] * r, -h["n_v"] * vr - h["n_r"] * r]
    return f - np.array(crb) - np.array(ca) - np.array(d0)


def rov_load(vf, nu, psi, env):
    """ROV: linear + quadratic damping on the relative velocity, Coriolis and Munk moment."""
    h = vf["plant"]["hull"]
    u, v, r = nu
    uc, vc = flow_body(env["cur_speed"], env["cur_from"], psi)
    ur, vr = u - uc, v - vc
    m = h["mass_kg"]
    c0 = -m * v * r + h["y_vdot"] * vr * r
    c1 = m * u * r - h["x_udot"] * ur * r
    c3 = -h["y_vdot"] * vr * ur + h["x_udot"] * ur * vr
    return np.array([
        -c0 + h["x_u"] * ur + h["x_uu"] * abs(ur) * ur,
        -c1 + h["y_v"] * vr + h["y_vv"] * abs(vr) * vr,
        -c3 + h["n_r"] * r + h["n_rr"] * abs(r) * r])


def slope(fn, vf, nu, psi, env):
    """-d load / d nu (3 x 3) by central differences."""
    steps = [1e-3, 1e-3, 1e-5]
    jac = np.zeros((3, 3))
    for k in range(3):
        a, b = list(nu), list(nu)
        a[k] += steps[k]
        b[k] -= steps[k]
        jac[:, k] = -(fn(vf, a, psi, env) - fn(vf, b, psi, env)) / (2.0 * steps[k])
    return jac


def environment(sc):
    e = sc.get("environment", {})
    c, w = e.get("current", {}), e.get("wind", {})
    return {"cur_speed": float(c.get("speed_m_s", 0.0)), "cur_from": float(c.get("from_deg", 0.0)),
            "wind_speed": float(w.get("speed_m_s", 0.0)), "wind_from": float(w.get("from_deg", 0.0))}


def operating_points(sc, speed, r_max_deg):
    """(label, nu, psi, axes counted) per operating point of a scenario."""
    mode = sc["scenario"]["mode"]
    if mode == "dp":
        psi = math.radians(sc["setpoint"]["heading_deg"])
        return [(f"at rest, heading {sc['setpoint']['heading_deg']:g} deg", (0.0, 0.0, 0.0), psi,
                 (True, True, True))]
    u = speed if speed is not None else float(sc.get("track", {}).get("speed_m_s", 0.0))
    wps = sc["waypoint"]
    out = []
    for k in range(1, len(wps)):
        psi = math.radians(wps[k]["heading_deg"])
        out.append((f"leg {k} at {u:g} m/s, heading {wps[k]['heading_deg']:g} deg", (u, 0.0, 0.0),
                    psi, (True, True, True)))
        # the turn to the leg's heading, at half the guidance's yaw-rate limit: counts for yaw
        # only (yaw damping is quadratic; at r = 0 it is the small linear part alone)
        out.append((f"turn {k} at {0.5 * r_max_deg:g} deg/s", (0.0, 0.0, 0.5 * math.radians(
            r_max_deg)), psi, (False, False, True)))
    return out


def closed_loop_eig(vf, sc, env):
    """DP stability check (tanker): eigenvalues of the plant's 3-DOF motion at rest at the set
    point, linearised, under the vessel's [control] PD at the control point (no lever-arm
    moment, as hf_controller; the integral and bias are slow and left out: the mean load at rest
    is fed forward). Perfect state feedback, ideal thrusters: a positive real part is an
    instability of the gains on this hull, before any estimator or thruster lag."""
    h, ctl = vf["plant"]["hull"], vf["control"]
    m = h["mass_kg"]
    M = np.array([[m - h["x_udot"], 0, 0], [0, m - h["y_vdot"], m * h.get("xg_m", 0.0) - h["y_rdot"]],
                  [0, m * h.get("xg_m", 0.0) - h["y_rdot"], h["iz_kg_m2"] - h["n_rdot"]]])
    kp, kd = np.array(ctl["kp"]), np.array(ctl["kd"])
    cpx, cpy = vf["vessel"]["control_point_m"]
    psi0 = math.radians(sc["setpoint"]["heading_deg"])
    sp = sc["setpoint"]["pos_ned_m"]
    tau_ff = -tanker_load(vf, [0.0, 0.0, 0.0], psi0, env)

    def f(x):
        n, e, psi, u, v, r = x
        c, s_ = math.cos(psi), math.sin(psi)
        ex, ey = sp[0] - (n + c * cpx - s_ * cpy), sp[1] - (e + s_ * cpx + c * cpy)
        eb = np.array([c * ex + s_ * ey, -s_ * ex + c * ey, math.remainder(psi0 - psi, 2 * math.pi)])
        edot = np.array([-(u - r * cpy), -(v + r * cpx), -r])
        tau = kp * eb + kd * edot + tau_ff
        acc = np.linalg.solve(M, tau + tanker_load(vf, [u, v, r], psi, env))
        return np.array([c * u - s_ * v, s_ * u + c * v, r, *acc])

    c0, s0 = math.cos(psi0), math.sin(psi0)
    x0 = np.array([sp[0] - c0 * cpx + s0 * cpy, sp[1] - s0 * cpx - c0 * cpy, psi0, 0, 0, 0])
    steps = [1e-3, 1e-3, 1e-5, 1e-4, 1e-4, 1e-6]
    jac = np.zeros((6, 6))
    for k in range(6):
        a, b = x0.copy(), x0.copy()
        a[k] += steps[k]
        b[k] -= steps[k]
        jac[:, k] = (f(a) - f(b)) / (2.0 * steps[k])
    return sorted(np.linalg.eigvals(jac), key=lambda z: -z.real)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("vessel")
    ap.add_argument("scenarios", nargs="+")
    ap.add_argument("--speed", type=float, help="track speed, m/s (default: the scenario's)")
    ap.add_argument("--eig", action="store_true",
                    help="DP (tanker): closed-loop eigenvalues of the [control] PD on the plant")
    a = ap.parse_args(argv)
    vf = load(a.vessel)
    model = vf["plant"]["model"]
    fn = {"tanker3": tanker_load, "rov4": rov_load}[model]
    rows, used = [], []
    r_max_deg = float(vf.get("guidance", {}).get("max_yaw_rate_deg_s", 0.0))
    for path in a.scenarios:
        sc = load(path)
        env = environment(sc)
        for label, nu, psi, axes in operating_points(sc, a.speed, r_max_deg):
            d = slope(fn, vf, nu, psi, env)
            rows.append(np.diag(d))
            used.append(axes)
        if a.eig and model == "tanker3" and sc["scenario"]["mode"] == "dp":
            ev = closed_loop_eig(vf, sc, env)
            print(f"  closed loop, largest real parts: " + ", ".join(
                f"{z.real:+.5f}{z.imag:+.5f}j" for z in ev[:3:2]) + (
                "  UNSTABLE" if ev[0].real > 0 else ""))
            print(f"{os.path.basename(path)}: {label}: damping {np.diag(d)[0]:.3g} N s/m, "
                  f"{np.diag(d)[1]:.3g} N s/m, {np.diag(d)[2]:.3g} N m s/rad; "
                  f"cross terms Y_r {d[1, 2]:.3g}, N_v {d[2, 1]:.3g}")
    rows, used = np.array(rows), np.array(used)
    mean = np.array([rows[used[:, j], j].mean() for j in range(3)])
    lin = [-vf["plant"]["hull"][k] for k in ("x_u", "y_v", "n_r")]
    print(f"plant D(0) alone: {lin[0]:.3g}, {lin[1]:.3g}, {lin[2]:.3g}")
    print(f"mean over the operating points ({used.sum(axis=0)[0]}, {used.sum(axis=0)[1]}, "
          f"{used.sum(axis=0)[2]} per axis):")
    print(f"damp_lin = [{mean[0]:.3g}, {mean[1]:.3g}, {mean[2]:.3g}]")
    return 0


if __name__ == "__main__":
    sys.exit(main())
