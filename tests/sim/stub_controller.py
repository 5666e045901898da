#!/usr/bin/env python3
"""A minimal stand-in for hf-controller with the same command line, for testing tools/sim's
plumbing (processes, namespaces, logging, summary, report) without the real controller.

usage: stub_controller.py --vessel FILE [--lockstep] [--lcm-url URL] [--duration S] [--quiet]

Lockstep: answers every HF_MEAS with an HF_CMD of the same seq and publishes HF_STATUS. The
control law is deliberately simple and NOT the holdfast controller: body-frame PD with the
vessel file's kp/kd on the hull origin's error, least-squares allocation over the horizontal
thrusters (azimuths and the rudder-propeller as free force vectors, then clipped to their
rating and angle range), a PD depth loop on the vertical thrusters; a track is followed by
chasing each waypoint until within the acceptance radius, the target held at most 3 m ahead.
Exits 0 on SIGTERM after printing a summary.
"""
import argparse
import math
import os
import select
import signal
import sys
import time
import tomllib

import numpy as np

import lcm
import holdfast


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--vessel", required=True)
    ap.add_argument("--lockstep", action="store_true")
    ap.add_argument("--lcm-url", default="udpm://239.255.76.67:7667?ttl=0")
    ap.add_argument("--duration", type=float)
    ap.add_argument("--rate-hz", type=float)  # accepted for tools/sim --realtime; answers every HF_MEAS
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args()
    with open(a.vessel, "rb") as f:
        v = tomllib.load(f)
    thr = v["thruster"]
    n = len(thr)
    cp = v["vessel"].get("control_point_m", [0.0, 0.0])
    kp = np.array(v["control"]["kp"])
    kd = np.array(v["control"]["kd"])
    cols, owner = [], []
    for i, t in enumerate(thr):
        x, y = t["position_m"][0], t["position_m"][1]
        if t["type"] in ("azimuth", "main_rudder"):
            cols += [[1.0, 0.0, -y], [0.0, 1.0, x]]
            owner += [(i, 0), (i, 1)]
        elif t["type"] in ("tunnel", "fixed"):
            al = math.radians(t.get("direction_deg", 0.0))
            cols.append([math.cos(al), math.sin(al), x * math.sin(al) - y * math.cos(al)])
            owner.append((i, -1))
    T = np.array(cols).T
    st = {"sp": None, "wps": None, "wp": 0, "accept": 1.0, "depth": None, "ticks": 0,
          "stop": False, "last_z": None, "avail": (1 << n) - 1}
    lc = lcm.LCM(a.lcm_url)

    def on_sp(_c, data):
        m = holdfast.setpoint_t.decode(data)
        st["sp"] = m
        if math.isfinite(m.depth_m):
            st["depth"] = m.depth_m

    def on_wps(_c, data):
        m = holdfast.waypoints_t.decode(data)
        if st["wps"] is None:
            st["wps"] = [(m.north_m[k], m.east_m[k], m.heading_rad[k], m.depth_m[k])
                         for k in range(m.n_waypoints)]
            st["wp"] = max(1, m.start_index)
            st["accept"] = m.accept_radius_m

    def on_fb(_c, data):
        m = holdfast.thruster_feedback_t.decode(data)
        mask = 0
        for i in range(n):
            if not m.fault_flags[i] & (1 | 2):
                mask |= 1 << i
        st["avail"] = mask

    def on_meas(_c, data):
        m = holdfast.measurement_t.decode(data)
        sp = st["sp"]
        px, py, psi = m.pos_ned_m[0], m.pos_ned_m[1], m.heading_rad
        u, vv, r = m.vel_body_m_s[0], m.vel_body_m_s[1], m.yaw_rate_rad_s
        c, s = math.cos(psi), math.sin(psi)
        tau = np.zeros(3)
        wp_index = -1
        if sp is not None and all(map(math.isfinite, (px, py, psi))):
            if st["wps"]:
                k = min(st["wp"], len(st["wps"]) - 1)
                tn, te, th, _ = st["wps"][k]
                if math.hypot(tn - px, te - py) <= st["accept"] and k < len(st["wps"]) - 1:
                    st["wp"] += 1
                wp_index = k
                dn, de = tn - px, te - py
                d = math.hypot(dn, de)
                if d > 3.0:
                    dn, de = dn * 3.0 / d, de * 3.0 / d
                hd = th
            else:
                hd = sp.heading_rad
                # origin target: control point target minus R(psi_sp) cp
                ch, sh = math.cos(hd), math.sin(hd)
                dn = sp.pos_ned_m[0] - (ch * cp[0] - sh * cp[1]) - px
                de = sp.pos_ned_m[1] - (sh * cp[0] + ch * cp[1]) - py
            ex, ey = c * dn + s * de, -s * dn + c * de
            epsi = (hd - psi + math.pi) % (2 * math.pi) - math.pi
            vel = [u if math.isfinite(u) else 0.0, vv if math.isfinite(vv) else 0.0,
                   r if math.isfinite(r) else 0.0]
            tau = kp * np.array([ex, ey, epsi]) - kd * np.array(vel)
        avail_cols = [j for j, (i, _) in enumerate(owner) if st["avail"] >> i & 1]
        f_ext = np.zeros(len(owner))
        if avail_cols:
            f_ext[avail_cols] = np.linalg.lstsq(T[:, avail_cols], tau, rcond=None)[0]
        thrust = [0.0] * 16
        angle = [0.0] * 16
        for j, (i, comp) in enumerate(owner):
            t = thr[i]
            if comp == -1:
                thrust[i] = float(np.clip(f_ext[j], -t["max_thrust_rev_N"], t["max_thrust_fwd_N"]))
            elif comp == 0:
                fx, fy = f_ext[j], f_ext[j + 1]
                ang = math.atan2(fy, fx)
                lo, hi = math.radians(t["angle_min_deg"]), math.radians(t["angle_max_deg"])
                ang = min(max(ang, lo), hi)
                mag = fx * math.cos(ang) + fy * math.sin(ang)
                thrust[i] = float(np.clip(mag, -t["max_thrust_rev_N"], t["max_thrust_fwd_N"]))
                angle[i] = ang
        if st["depth"] is not None and math.isfinite(m.depth_m):
            z = m.depth_m
            w = 0.0 if st["last_z"] is None else (z - st["last_z"]) / 0.1
            st["last_z"] = z
            dep = v.get("depth", {})
            fz = dep.get("kp_N_m", 400.0) * (st["depth"] - z) - dep.get("kd_N_s_m", 300.0) * w
            vert = [i for i, t in enumerate(thr) if t["type"] == "vertical"]
            for i in vert:
                thrust[i] = float(np.clip(fz / len(vert), -thr[i]["max_thrust_rev_N"],
                                          thr[i]["max_thrust_fwd_N"]))
        achieved = np.zeros(3)
        for j, (i, comp) in enumerate(owner):
            if comp == -1:
                achieved += T[:, j] * thrust[i]
            elif comp == 0:
                achieved += T[:, j] * thrust[i] * math.cos(angle[i]) + \
                    T[:, j + 1] * thrust[i] * math.sin(angle[i])
        cmd = holdfast.thruster_command_t()
        cmd.timestamp_us = int(time.time() * 1e6)
        cmd.seq = m.seq
        cmd.meas_sim_time_us = m.sim_time_us
        cmd.n_thrusters = n
        cmd.mode = holdfast.thruster_command_t.MODE_TRACK if st["wps"] else \
            holdfast.thruster_command_t.MODE_DP
        cmd.thrust_N = thrust
        cmd.rpm = [math.nan] * 16
        cmd.angle_rad = angle
        cmd.enabled_mask = st["avail"]
        lc.publish("HF_CMD", cmd.encode())
        s_ = holdfast.controller_status_t()
        s_.timestamp_us = cmd.timestamp_us
        s_.meas_sim_time_us = m.sim_time_us
        s_.seq = m.seq
        s_.mode = cmd.mode
        s_.alloc_method = 0
        s_.est_pose = [px, py, psi]
        s_.est_vel = [u, vv, r]
        s_.ref_pose = [math.nan] * 3
        s_.error = [0.0] * 3
        s_.tau_demand = [float(x) for x in tau]
        s_.tau_integral = [0.0] * 3
        s_.tau_alloc = [float(x) for x in achieved]
        s_.available_mask = st["avail"]
        s_.waypoint_index = wp_index
        s_.cp_distance_m = math.nan
        lc.publish("HF_STATUS", s_.encode())
        st["ticks"] += 1

    lc.subscribe("HF_MEAS", on_meas)
    lc.subscribe("HF_SETPOINT", on_sp)
    lc.subscribe("HF_WAYPOINTS", on_wps)
    lc.subscribe("HF_THR_FB", on_fb)
    signal.signal(signal.SIGTERM, lambda *_: st.update(stop=True))
    signal.signal(signal.SIGINT, lambda *_: st.update(stop=True))
    while not st["stop"]:
        try:
            rd, _, _ = select.select([lc.fileno()], [], [], 0.2)
        except InterruptedError:
            continue
        if rd:
            lc.handle()
    print(f"stub-controller summary: vessel {os.path.basename(a.vessel)}\n  ticks             {st['ticks']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
