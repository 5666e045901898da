"""Read a run's lcm.log (lcm-logger, every channel) into numpy arrays with the generated
`holdfast` Python types (build/<preset>/python on PYTHONPATH), and read the scenario and
vessel files with tomllib (both are valid TOML 1.0, docs/scenarios.md)."""
import math
import os
import tomllib

import numpy as np


def load_toml(path):
    with open(path, "rb") as f:
        return tomllib.load(f)


def resolve_vessel(scenario_path, vessel, root):
    """The scenario's vessel path: relative to the scenario's folder, then to the repo root,
    or absolute (docs/scenarios.md)."""
    if os.path.isabs(vessel):
        return vessel
    p = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(scenario_path)), vessel))
    if os.path.exists(p):
        return p
    return os.path.normpath(os.path.join(root, vessel))


def thruster_table(vessel_doc):
    """Per thruster index: id, name, type, fwd/rev rating N, k, angle limits rad (None for
    fixed-direction types), speed rate rpm/s."""
    out = []
    for th in vessel_doc.get("thruster", []):
        steer = th.get("type") in ("azimuth", "main_rudder")
        out.append({
            "id": th["id"], "name": th.get("name", str(th["id"])), "type": th.get("type"),
            "max_fwd_N": float(th["max_thrust_fwd_N"]), "max_rev_N": float(th["max_thrust_rev_N"]),
            "k_N_s2": float(th["thrust_coeff_N_s2"]),
            "angle_min_rad": math.radians(th["angle_min_deg"]) if steer else None,
            "angle_max_rad": math.radians(th["angle_max_deg"]) if steer else None,
            "speed_rate_rpm_s": float(th.get("speed_rate_rpm_s", float("inf"))),
            "direction_deg": float(th.get("direction_deg", 0.0)),
            "power_group": th.get("power_group"),
        })
    return out


def load_log(path, n_thr):
    """Decode HF_CMD, HF_STATUS, HF_THR_FB (and count every channel) from an LCM log.
    Returns a dict of numpy arrays; 'order' arrays give each message's position in the log
    (receipt order), so one can ask "the first command after this feedback"."""
    import lcm
    import holdfast

    counts = {}
    cmd = {"seq": [], "t_us": [], "thrust": [], "rpm": [], "angle": [], "enabled": [], "n": [],
           "order": []}
    stat = {"seq": [], "t_us": [], "tau_demand": [], "tau_alloc": [], "tau_integral": [],
            "flags": [], "avail": [], "wp": [], "cp_dist": [], "tick_us": [], "n_sat": [],
            "n_over": [], "n_bad": [], "mode": [], "core_status": [], "order": []}
    fb = {"faults": [], "thrust": [], "order": []}
    log = lcm.EventLog(path, "r")
    for i, ev in enumerate(log):
        counts[ev.channel] = counts.get(ev.channel, 0) + 1
        if ev.channel == "HF_CMD":
            m = holdfast.thruster_command_t.decode(ev.data)
            cmd["seq"].append(m.seq)
            cmd["t_us"].append(m.meas_sim_time_us)
            cmd["thrust"].append(m.thrust_N[:n_thr])
            cmd["rpm"].append(m.rpm[:n_thr])
            cmd["angle"].append(m.angle_rad[:n_thr])
            cmd["enabled"].append(m.enabled_mask)
            cmd["n"].append(m.n_thrusters)
            cmd["order"].append(i)
        elif ev.channel == "HF_STATUS":
            m = holdfast.controller_status_t.decode(ev.data)
            stat["seq"].append(m.seq)
            stat["t_us"].append(m.meas_sim_time_us)
            stat["tau_demand"].append(m.tau_demand)
            stat["tau_alloc"].append(m.tau_alloc)
            stat["tau_integral"].append(m.tau_integral)
            stat["flags"].append(m.flags)
            stat["avail"].append(m.available_mask)
            stat["wp"].append(m.waypoint_index)
            stat["cp_dist"].append(m.cp_distance_m)
            stat["tick_us"].append(m.tick_time_us)
            stat["n_sat"].append(m.n_saturated)
            stat["n_over"].append(m.n_overruns)
            stat["n_bad"].append(m.n_bad_meas)
            stat["mode"].append(m.mode)
            stat["core_status"].append(m.core_status)
            stat["order"].append(i)
        elif ev.channel == "HF_THR_FB":
            m = holdfast.thruster_feedback_t.decode(ev.data)
            fb["faults"].append(m.fault_flags[:n_thr])
            fb["thrust"].append(m.thrust_N[:n_thr])
            fb["order"].append(i)
    log.close()

    def arr(d):
        out = {}
        for k, v in d.items():
            out[k] = np.asarray(v, dtype=np.int64 if k == "order" else float)
        return out

    return {"counts": counts, "cmd": arr(cmd), "status": arr(stat), "fb": arr(fb)}
