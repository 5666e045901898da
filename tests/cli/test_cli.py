#!/usr/bin/env python3
"""hf-core command-line tests (registered in tests/cli/CMakeLists.txt, one CTest test per case).

    test_cli.py --exe PATH/hf-core [--emulator "qemu-aarch64-static -L /"] --src REPO CASE

References are independent of the C code: the vessel files are read with Python's tomllib and
T, W, the minimum-norm / minimum-power closed forms are computed with numpy.
"""
import argparse
import json
import math
import os
import shlex
import subprocess
import sys
import tomllib

import numpy as np

ARGS = None
FLOAT = False  # float core build (tolerances)


def run(*argv, expect_rc=None):
    cmd = shlex.split(ARGS.emulator) + [ARGS.exe] + list(argv)
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if expect_rc is not None and p.returncode != expect_rc:
        raise AssertionError(f"{' '.join(argv)}: rc {p.returncode}, expected {expect_rc}\n"
                             f"stdout: {p.stdout[:2000]}\nstderr: {p.stderr[:2000]}")
    return p


def vessel(name):
    return os.path.join(ARGS.src, "config", "vessels", name + ".toml")


def check(cond, msg):
    if not cond:
        raise AssertionError(msg)


def ref_T(doc):
    """T (3 x m), labels, thruster index per column, from the TOML file ([ROV-Walsh] and [DP-tanker] layout rules)."""
    cols, labels, thr = [], [], []
    for i, t in enumerate(doc["thruster"]):
        x, y, _ = t["position_m"]
        if t["type"] in ("tunnel", "fixed"):
            a = math.radians(t["direction_deg"])
            cols.append([math.cos(a), math.sin(a), x * math.sin(a) - y * math.cos(a)])
            labels.append(t["name"] + ":axial")
            thr.append(i)
        elif t["type"] in ("azimuth", "main_rudder"):
            cols.append([1.0, 0.0, -y])
            cols.append([0.0, 1.0, x])
            labels += [t["name"] + ":fx", t["name"] + ":fy"]
            thr += [i, i]
    return np.array(cols).T, labels, thr


def load_doc(name):
    with open(vessel(name), "rb") as f:
        return tomllib.load(f)


def rel_close(a, b, rtol, atol_scale=None):
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = atol_scale if atol_scale is not None else max(1.0, float(np.max(np.abs(b))))
    return np.all(np.abs(a - b) <= rtol * scale)


# ---- cases ---------------------------------------------------------------------------------

def case_help():
    p = run("--help", expect_rc=0)
    check("describe" in p.stdout and "alloc" in p.stdout, "--help lists the commands")
    p = run(expect_rc=2)
    check("usage" in p.stderr, "no command: usage on stderr")
    p = run("frobnicate", expect_rc=2)
    check("unknown command 'frobnicate'" in p.stderr, p.stderr)
    for c in ("describe", "alloc"):
        p = run(c, "--help", expect_rc=0)
        check(p.stdout.startswith("usage: hf-core " + c), p.stdout)


def case_usage_errors():
    tk = vessel("shuttle_tanker")
    bad = [
        ["describe"],
        ["describe", "--vessel"],
        ["describe", "--vessel", tk, "--jsn"],
        ["describe", "--vessel", tk, "--vessel", tk],
        ["describe", "extra", "--vessel", tk],
        ["alloc", "--vessel", tk],
        ["alloc", "--tau", "1,2,3"],
        ["alloc", "--vessel", tk, "--tau", "1,2"],
        ["alloc", "--vessel", tk, "--tau", "1,2,3,4"],
        ["alloc", "--vessel", tk, "--tau", "1,2,nan"],
        ["alloc", "--vessel", tk, "--tau", "1,2,inf"],
        ["alloc", "--vessel", tk, "--tau", "1e999,0,0"],
        ["alloc", "--vessel", tk, "--tau", "a,b,c"],
        ["alloc", "--vessel", tk, "--tau", "1,,3"],
        ["alloc", "--vessel", tk, "--tau", ""],
        ["alloc", "--vessel", tk, "--tau", "1,2,3", "--method", "lsq"],
        ["alloc", "--vessel", tk, "--tau", "1,2,3", "--failed", "99"],
        ["alloc", "--vessel", tk, "--tau", "1,2,3", "--failed", "1,x"],
        ["alloc", "--vessel", tk, "--tau", "1,2,3", "--failed-group", "42"],
        ["alloc", "--vessel", tk, "--tau", "1,2,3", "--failed-group"],
        ["alloc", "--vessel", tk, "--tau", "1,2,3", "--fail", "1"],
    ]
    for argv in bad:
        p = run(*argv, expect_rc=2)
        check(p.stderr.startswith("hf-core "), f"{argv}: stderr names the tool: {p.stderr!r}")
        check(p.stdout == "", f"{argv}: nothing on stdout")


def case_bad_files():
    p = run("describe", "--vessel", "/nonexistent/x.toml", expect_rc=1)
    check("/nonexistent/x.toml: cannot open" in p.stderr, p.stderr)
    p = run("describe", "--vessel", os.path.join(ARGS.src, "config"), expect_rc=1)
    bad_dir = os.path.join(ARGS.src, "tests", "cli", "bad")
    files = sorted(f for f in os.listdir(bad_dir) if f.endswith(".toml"))
    check(len(files) >= 4, "bad fixtures present")
    for f in files:
        path = os.path.join(bad_dir, f)
        with open(path) as fh:
            expect = fh.readline().split("expect: ", 1)[1].strip()
        for cmd in (["describe", "--vessel", path, "--json"],
                    ["alloc", "--vessel", path, "--tau", "1,2,3", "--json"]):
            p = run(*cmd, expect_rc=1)
            check(p.stdout == "", f"{f}: nothing on stdout")
            check(f"{path}:" in p.stderr and expect in p.stderr,
                  f"{f}: stderr {p.stderr!r} lacks file:line and {expect!r}")


def case_describe_matches_reference():
    for name in ("shuttle_tanker", "rov_ukwial"):
        doc = load_doc(name)
        p = run("describe", "--vessel", vessel(name), "--json", expect_rc=0)
        d = json.loads(p.stdout)
        check(d["schema"] == "holdfast.describe/1", "schema tag")
        check(d["vessel"]["name"] == doc["vessel"]["name"], "name")
        check(d["vessel"]["allocation"] == doc["vessel"]["allocation"], "allocation")
        T, labels, thr = ref_T(doc)
        rtol = 1e-6 if FLOAT else 1e-12
        M = np.array(d["T"]["matrix"])
        check(M.shape == T.shape, f"{name}: T shape {M.shape} vs {T.shape}")
        for r in range(3):
            check(rel_close(M[r], T[r], rtol, max(1.0, np.max(np.abs(T[r])))),
                  f"{name}: T row {r}: {M[r]} vs {T[r]}")
        check([c["label"] for c in d["T"]["columns"]] == labels, f"{name}: labels")
        check([c["thruster_index"] for c in d["T"]["columns"]] == thr, f"{name}: col->thr")
        check(d["T"]["rank"] == 3, "rank 3")
        fwd = np.array([doc["thruster"][i]["max_thrust_fwd_N"] for i in thr])
        check(rel_close(d["W"]["diag"], 1.0 / fwd**2, 1e-6, float(np.max(1.0 / fwd**2))),
              f"{name}: W = 1/fwd^2")
        check(len(d["thrusters"]) == len(doc["thruster"]), "thruster count")
        for t, tf in zip(d["thrusters"], doc["thruster"]):
            for k in ("id", "name", "type", "power_group"):
                check(t[k] == tf[k], f"{name}: thruster {tf['id']} {k}")
            for k in ("max_thrust_fwd_N", "max_thrust_rev_N", "thrust_coeff_N_s2",
                      "speed_rate_rpm_s", "time_const_s"):
                check(abs(t[k] - tf[k]) <= 1e-6 * max(1.0, abs(tf[k])),
                      f"{name}: thruster {tf['id']} {k}: {t[k]} vs {tf[k]}")
            for k in ("angle_min_deg", "angle_max_deg", "angle_rate_deg_s"):
                if k in tf:
                    check(abs(t[k] - tf[k]) <= 1e-4, f"{name}: {k}")
                else:
                    check(t[k] is None, f"{name}: {k} null where it does not apply")
        groups = {}
        for tf in doc["thruster"]:
            groups.setdefault(tf["power_group"], []).append(tf["id"])
        got = {g["group"]: g["thruster_ids"] for g in d["power_groups"]}
        check(got == groups, f"{name}: power groups {got} vs {groups}")
        check([g["group"] for g in d["power_groups"]] == sorted(groups), "groups sorted")
        # Stable output: byte-identical on a second run.
        p2 = run("describe", "--vessel", vessel(name), "--json", expect_rc=0)
        check(p2.stdout == p.stdout, "describe output is deterministic")
        top = list(d.keys())
        check(top == ["schema", "file", "vessel", "n_thrusters", "thrusters", "power_groups",
                      "T", "W", "walsh", "control", "guidance", "estimator", "depth"],
              f"documented top-level key order: {top}")
        if name == "rov_ukwial":
            # T = Q W' with sequency rows 1, 2, 3 (walsh-allocation.md), q = (c, s, a s - b c).
            c = math.cos(math.pi / 4)
            w = d["walsh"]
            check(w["structured"] and w["rows"] == [1, 2, 3] and w["null_rows"] == [0],
                  f"ROV Walsh structure: {w}")
            check(rel_close(w["q"], [c, c, 0.5 * c - 0.25 * c], 1e-6), f"q: {w['q']}")
        else:
            check(not d["walsh"]["structured"] and d["walsh"]["rows"] == [], "tanker: no Walsh")
    p = run("describe", "--vessel", vessel("rov_ukwial"), expect_rc=0)
    check("H1 fwd stbd:axial" in p.stdout, "text output lists the columns")
    # Every shipped vessel file loads.
    vdir = os.path.join(ARGS.src, "config", "vessels")
    for f in sorted(os.listdir(vdir)):
        if f.endswith(".toml"):
            run("describe", "--vessel", os.path.join(vdir, f), "--json", expect_rc=0)


def alloc_json(name, tau, *extra):
    p = run("alloc", "--vessel", vessel(name), "--tau", ",".join(repr(float(t)) for t in tau),
            "--json", *extra, expect_rc=0)
    return json.loads(p.stdout)


def check_limits(doc, d, name):
    """Every thruster command finite and within its rating (tiny float slack)."""
    slack = 1e-5 if FLOAT else 1e-9
    for t, tf in zip(d["thrusters"], doc["thruster"]):
        th = t["thrust_N"]
        check(th is not None and math.isfinite(th), f"{name}: finite thrust {t}")
        check(th <= tf["max_thrust_fwd_N"] * (1 + slack) + 1e-9, f"{name}: fwd limit {t}")
        check(-th <= tf["max_thrust_rev_N"] * (1 + slack) + 1e-6 * tf["max_thrust_fwd_N"],
              f"{name}: rev limit {t}")
        check(all(v is not None for v in d["f_N"]), "finite f")
        if "angle_min_deg" in tf and tf["type"] == "main_rudder":
            check(tf["angle_min_deg"] - 1e-3 <= t["angle_deg"] <= tf["angle_max_deg"] + 1e-3,
                  f"{name}: rudder angle {t}")


def case_alloc_walsh_rov():
    doc = load_doc("rov_ukwial")
    T, _, _ = ref_T(doc)
    rtol = 1e-5 if FLOAT else 1e-10
    rng = np.random.default_rng(7)
    for k in range(12):
        tau = rng.uniform([-600, -600, -150], [600, 600, 150]) * (0.2 if k < 6 else 1.0)
        d = alloc_json("rov_ukwial", tau, "--method", "walsh")
        check(d["method"] == "walsh", "walsh used")
        f = np.array(d["f_N"])
        if d["status"] == "ok":
            check(rel_close(f, np.linalg.pinv(T) @ tau, rtol, 750.0), f"f = pinv(T) tau: {f}")
            check(rel_close(T @ f, tau, rtol, 750.0), "T f = tau")
        check_limits(doc, d, "rov")
        check(abs(d["cost"] - float(np.sum((f / 750.0) ** 2))) <= 1e-6 * max(1.0, d["cost"]),
              "cost = f^T W f")
    # One failed thruster: f3 = 0, tau kept, minimum norm over the other three.
    tau = np.array([100.0, 50.0, 20.0])
    d = alloc_json("rov_ukwial", tau, "--failed", "3")
    f = np.array(d["f_N"])
    check(d["failed_ids"] == [3] and d["thrusters"][2]["failed"], "failed id reported")
    check(f[2] == 0.0 and d["thrusters"][2]["thrust_N"] == 0.0, "failed thruster at zero")
    keep = [0, 1, 3]
    check(rel_close(f[keep], np.linalg.solve(T[:, keep], tau), rtol, 750.0),
          f"3 working thrusters: the unique solution {f}")
    check(rel_close(T @ f, tau, rtol, 750.0), "tau kept with one failure")
    check(d["status"] == "ok", d["status"])
    # Two failures: under-actuated, said so.
    d = alloc_json("rov_ukwial", tau, "--failed", "1,3")
    check(d["status"] == "underactuated", f"two failures: {d['status']}")
    check(d["f_N"][0] == 0.0 and d["f_N"][2] == 0.0, "failed at zero")
    check_limits(doc, d, "rov")
    # Tiny (subnormal) and zero demands are valid input: zero or tiny thrust, status ok.
    d = alloc_json("rov_ukwial", [-1e-300, 5e-324, 0.0])
    check(d["status"] == "ok" and max(abs(v) for v in d["f_N"]) < 1e-290, "tiny tau")
    # Huge demands: saturated, within limits, finite.
    d = alloc_json("rov_ukwial", [1e30, -1e30, 1e30])
    check(d["status"] == "saturated", d["status"])
    check_limits(doc, d, "rov huge")
    if FLOAT:  # beyond FLT_MAX: refused as a usage error, not passed to the core as inf
        p = run("alloc", "--vessel", vessel("rov_ukwial"), "--tau", "1e300,0,0", expect_rc=2)
        check("overflows" in p.stderr, p.stderr)
    else:
        d = alloc_json("rov_ukwial", [1e300, -1e300, 1e300])
        check(d["status"] == "saturated", d["status"])
        check_limits(doc, d, "rov huge")
    # Power group of a vertical thruster: horizontal allocation unchanged.
    d1 = alloc_json("rov_ukwial", tau)
    d2 = alloc_json("rov_ukwial", tau, "--failed-group", "5")
    check(d1["f_N"] == d2["f_N"], "vertical failure leaves horizontal f alone")
    check(d1["method"] == "walsh", "file's method used by default")


def case_alloc_minpower_tanker():
    doc = load_doc("shuttle_tanker")
    T, _, thr = ref_T(doc)
    fwd = np.array([doc["thruster"][i]["max_thrust_fwd_N"] for i in thr])
    Winv = np.diag(fwd**2)
    rtol = 1e-4 if FLOAT else 1e-8
    # Small demand, no constraint active: the [DP-tanker] eq. 23 closed form.
    tau = np.array([1e5, 2e5, 1e7])
    d = alloc_json("shuttle_tanker", tau)
    check(d["method"] == "minpower" and d["status"] == "ok", f"{d['method']} {d['status']}")
    f = np.array(d["f_N"])
    f_ref = Winv @ T.T @ np.linalg.solve(T @ Winv @ T.T, tau)
    check(rel_close(f, f_ref, rtol, 1e6), f"minpower f = W^-1 T^T (T W^-1 T^T)^-1 tau\n{f}\n{f_ref}")
    check(rel_close(T @ f, tau, rtol, 1e7), "T f = tau")
    check(rel_close(d["tau_achieved"], T @ f, rtol, 1e7), "tau_achieved = T f")
    check(abs(d["cost"] - float(np.sum((f / fwd) ** 2))) <= 1e-6 * max(1.0, d["cost"]), "cost")
    # Worst single failure (power group 1 = No.1 + No.3): zero there, closed form on the rest.
    d = alloc_json("shuttle_tanker", tau, "--failed-group", "1")
    f = np.array(d["f_N"])
    check(d["failed_ids"] == [1, 3] and d["failed_groups"] == [1], "group 1 = ids 1, 3")
    failed_cols = [j for j, i in enumerate(thr) if i in (0, 2)]
    check(all(f[j] == 0.0 for j in failed_cols), "failed columns zero")
    keep = [j for j in range(len(thr)) if j not in failed_cols]
    Tk = T[:, keep]
    Wk = np.diag(fwd[keep] ** 2)
    f_ref = Wk @ Tk.T @ np.linalg.solve(Tk @ Wk @ Tk.T, tau)
    if d["status"] == "ok":
        check(rel_close(f[keep], f_ref, rtol, 1e6), f"group 1 failed: closed form\n{f}")
    check(rel_close(T @ f, tau, rtol, 1e7), "tau kept after the worst single failure")
    # Large demands: never beyond a rating, status says so, all finite.
    rng = np.random.default_rng(11)
    for k in range(15):
        tau = rng.uniform([-4e6, -2e6, -4e8], [4e6, 2e6, 4e8])
        d = alloc_json("shuttle_tanker", tau)
        check_limits(doc, d, "tanker")
        check(d["status"] in ("ok", "saturated", "infeasible"), d["status"])
        if d["status"] == "ok":
            check(rel_close(d["tau_achieved"], tau, 1e-4, 1e7), "ok means tau met")
    # The Walsh method on a vessel without the structure: refused, exit 1.
    p = run("alloc", "--vessel", vessel("shuttle_tanker"), "--tau", "1,2,3", "--method", "walsh",
            expect_rc=1)
    check("Walsh" in p.stderr, p.stderr)
    # Text output.
    p = run("alloc", "--vessel", vessel("shuttle_tanker"), "--tau", "1e5,0,0", expect_rc=0)
    check("No.6 main prop+rudder" in p.stdout, "text output lists the thrusters")


def case_alloc_auto_method():
    """allocation = "auto": Walsh for the ROV's X layout, minimum power for the tanker (whose T
    has no Walsh structure), each giving exactly what the explicit method gives."""
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        for name, want in (("rov_ukwial", "walsh"), ("shuttle_tanker", "minpower")):
            with open(vessel(name)) as fh:
                text = fh.read()
            lines = [ln for ln in text.splitlines() if ln.startswith("allocation = ")]
            check(len(lines) == 1, f"{name}: one allocation line")
            path = os.path.join(tmp, name + "_auto.toml")
            with open(path, "w") as fh:
                fh.write(text.replace(lines[0], 'allocation = "auto"'))
            p = run("describe", "--vessel", path, "--json", expect_rc=0)
            check(json.loads(p.stdout)["vessel"]["allocation"] == "auto", "describe shows auto")
            for tau in ([100.0, 50.0, 20.0], [2e5, -1e5, 3e7] if want == "minpower" else
                        [300.0, -200.0, 60.0]):
                t = ",".join(repr(v) for v in tau)
                p = run("alloc", "--vessel", path, "--tau", t, "--json", expect_rc=0)
                d = json.loads(p.stdout)
                check(d["method"] == want, f"{name} auto: {d['method']}, expected {want}")
                e = alloc_json(name, tau, "--method", want)
                check(d["f_N"] == e["f_N"] and d["status"] == e["status"],
                      f"{name} auto = {want}: {d['f_N']} vs {e['f_N']}")


def case_describe_noise_levels():
    """describe shows the EKF noise levels in use: the defaults (docs/ekf.md) without the
    optional keys, the file's values (deg -> rad) with them, and bias_feedforward."""
    import tempfile
    d = json.loads(run("describe", "--vessel", vessel("shuttle_tanker"), "--json",
                       expect_rc=0).stdout)
    rt = 1e-6
    check(rel_close(d["estimator"]["meas_std"], [0.3, 0.3, math.radians(0.5)], rt, 1.0),
          f"default meas_std {d['estimator']}")
    check(rel_close(d["estimator"]["wave_std"], [0.5, 0.5, math.radians(0.5)], rt, 1.0),
          f"default wave_std {d['estimator']}")
    check(d["control"]["bias_feedforward"] is False, "bias_feedforward default false")
    d = json.loads(run("describe", "--vessel", vessel("rov_ukwial"), "--json",
                       expect_rc=0).stdout)
    check(rel_close(d["estimator"]["wave_std"], [0.05, 0.05, math.radians(0.2)], rt, 1.0),
          f"submerged default wave_std {d['estimator']}")
    with open(vessel("shuttle_tanker")) as fh:
        text = fh.read()
    text = text.replace("\nwave_damping = ", "\nmeas_std = [1.5, 2.5, 0.75]\nwave_std = [0.25, 0.5, 1.0]"
                        "\nwave_damping = ", 1)
    text = text.replace("\nti_s = ", "\nbias_feedforward = true\nti_s = ", 1)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "tanker_noise.toml")
        with open(path, "w") as fh:
            fh.write(text)
        d = json.loads(run("describe", "--vessel", path, "--json", expect_rc=0).stdout)
        check(rel_close(d["estimator"]["meas_std"], [1.5, 2.5, math.radians(0.75)], rt, 1.0),
              f"file meas_std {d['estimator']}")
        check(rel_close(d["estimator"]["wave_std"], [0.25, 0.5, math.radians(1.0)], rt, 1.0),
              f"file wave_std {d['estimator']}")
        check(d["control"]["bias_feedforward"] is True, "bias_feedforward from the file")
        # hf-core estimate starts from the file's meas_std (first row's std = meas_std).
        p = run_input(["estimate", "--vessel", path, "--dt", "0.1"], "0,1,2,3\n", 0)
        first = p.stdout.splitlines()[1].split(",")
        check(abs(float(first[13]) - 1.5) < 1e-5 and abs(float(first[14]) - 2.5) < 1e-5,
              f"estimate uses the file's meas_std: {first}")
        with open(path, "w") as fh:
            fh.write(text.replace("meas_std = [1.5, 2.5, 0.75]", "meas_std = [1.5, 0, 0.75]"))
        p = run("describe", "--vessel", path, "--json", expect_rc=1)
        check("estimator.meas_std: element 1 must be > 0" in p.stderr, p.stderr)


ESTIMATE_COLS = ("time_s,x_m,y_m,psi_deg,u_m_s,v_m_s,r_deg_s,bias_x_N,bias_y_N,bias_n_Nm,"
                 "wf_x_m,wf_y_m,wf_psi_deg,std_x_m,std_y_m,std_psi_deg,meas")


def run_input(argv, text, expect_rc):
    cmd = shlex.split(ARGS.emulator) + [ARGS.exe] + list(argv)
    p = subprocess.run(cmd, input=text, capture_output=True, text=True, timeout=120)
    if p.returncode != expect_rc:
        raise AssertionError(f"{' '.join(argv)}: rc {p.returncode}, expected {expect_rc}\n"
                             f"stdout: {p.stdout[:2000]}\nstderr: {p.stderr[:2000]}")
    return p


def case_estimate_rows_and_bad_input():
    """hf-core estimate: the documented columns, one output row per input row, missing
    and NaN measurements predicted through, bad rows / arguments refused with exit 2."""
    tk = vessel("shuttle_tanker")
    text = ("time_s,x_m,y_m,psi_deg\n# comment\n0,10,-5,179.9\n0.1,10,-5,-179.9\n"
            "0.2,nan,-5,180\n0.3,,,\n0.5,10,-5,180\n")
    p = run_input(["estimate", "--vessel", tk], text, 0)
    lines = p.stdout.splitlines()
    check(lines[0] == ESTIMATE_COLS, f"header {lines[0]!r}")
    rows = [ln.split(",") for ln in lines[1:]]
    # One output row per input row; the 2 dt gap before 0.5 is predicted through internally.
    check([r[0] for r in rows] == ["0.000000", "0.100000", "0.200000", "0.300000", "0.500000"],
          f"one row per input row: {rows}")
    meas = [r[-1] for r in rows]
    check(meas == ["init", "fused", "missing", "missing", "fused"], f"meas column {meas}")
    for r in rows:
        vals = [float(v) for v in r[1:-1]]
        check(all(math.isfinite(v) for v in vals), f"finite estimate {r}")
        check(-180.0 <= vals[2] < 180.0, f"heading wrapped to [-180, 180): {r}")
    # Across the +-180 deg wrap the LF heading stays near 180, not near 0.
    check(all(abs(abs(float(r[3])) - 180.0) < 1.0 for r in rows), "wrap handled")
    # The standard deviation grows while the measurement is missing.
    check(float(rows[3][13]) > float(rows[1][13]), "covariance grows in the dropout")
    # Vessel-file noise levels are used unless overridden: a larger --meas-std gives a larger
    # initial std (the first row's std is meas_std).
    p2 = run_input(["estimate", "--vessel", tk, "--meas-std", "2,2,1"], text, 0)
    check(abs(float(p2.stdout.splitlines()[1].split(",")[13]) - 2.0) < 1e-6, "--meas-std used")
    for bad_text in ("0,1,2,3\n0.1,1,x,3\n", "0,1,2,3\n0.1,1,2,3\n0.05,1,2,3\n",
                     "0,1,2\n", "0,1,2,3,4\n", "inf,1,2,3\n"):
        p = run_input(["estimate", "--vessel", tk], bad_text, 2)
        check(p.stderr.startswith("hf-core estimate: "), f"{bad_text!r}: {p.stderr!r}")
    for argv in (["estimate"], ["estimate", "--vessel", tk, "--dt", "0"],
                 ["estimate", "--vessel", tk, "--dt", "nan"],
                 ["estimate", "--vessel", tk, "--meas-std", "1,2"],
                 ["estimate", "--vessel", tk, "--wave-std", "1,-2,3"]):
        run_input(argv, "0,1,2,3\n", 2)
    run_input(["estimate", "--vessel", "/nonexistent/x.toml"], "0,1,2,3\n", 1)


CASES = {k[5:]: v for k, v in globals().items() if k.startswith("case_")}


def main():
    global ARGS, FLOAT
    ap = argparse.ArgumentParser()
    ap.add_argument("--exe", required=True)
    ap.add_argument("--emulator", default="")
    ap.add_argument("--src", required=True)
    ap.add_argument("--float", action="store_true", help="float core build: looser tolerances")
    ap.add_argument("case", choices=sorted(CASES))
    ARGS = ap.parse_args()
    FLOAT = ARGS.float
    CASES[ARGS.case]()
    print(f"test_cli {ARGS.case}: ok")


if __name__ == "__main__":
    try:
        main()
    except AssertionError as e:
        print(f"FAIL: {e}", file=sys.stderr)
        sys.exit(1)
