#!/usr/bin/env python3
"""External check of the EKF wave filter through `hf-core estimate` (docs/ekf.md).

Generates measured poses from a known LF + WF model with numpy (seeded), independent of the C
code: LF hull M nu' = -D nu + R^T b + tau with a constant earth-frame push and a slow known
thrust, WF motion per axis from x'' + 2 zeta w0 x' + w0^2 x = white noise (stationary std
given), plus white measurement noise. Runs hf-core estimate on it and prints the LF estimate's
RMS error against the raw measurement's RMS deviation from the true LF pose (the requirement asks for
<= 30 %) and the final bias estimate. Exit 1 if a ratio exceeds 0.3.

    gen_ekf.py --hf-core build/host/firmware/app/hf-core --vessel config/vessels/shuttle_tanker.toml
    gen_ekf.py --csv meas.csv            # only write the measurements (with truth columns)

Registered in CTest as test_cli__estimate_lf_error_below_30pct (tests/cli/CMakeLists.txt).
"""
import argparse
import csv
import io
import shlex
import subprocess
import sys

import numpy as np

# the paper's tanker (config/vessels/shuttle_tanker.toml): mass_diag, damp_lin, Tp, zeta.
M = np.array([1.92e8, 3.10e8, 1.45e12])
D = np.array([1.0e6, 4.0e6, 1.0e10])
TP, ZETA = 8.64, 0.1
WAVE_STD = np.array([0.5, 0.5, np.deg2rad(0.5)])
MEAS_STD = np.array([0.3, 0.3, np.deg2rad(0.5)])
B_TRUE = np.array([1.0e5, -5.0e4, 1.0e7])


def simulate(n, dt, seed=1):
    rng = np.random.default_rng(seed)
    w0 = 2 * np.pi / TP
    eta = np.array([10.0, -5.0, 0.3])
    nu = np.zeros(3)
    p = WAVE_STD / w0 * rng.standard_normal(3)
    w = WAVE_STD * rng.standard_normal(3)
    q = 4 * ZETA * w0 * WAVE_STD**2
    nsub = 10
    h = dt / nsub
    rows = []
    tau = np.zeros(3)
    for k in range(n):
        t = k * dt
        z = eta + w + MEAS_STD * rng.standard_normal(3)
        rows.append((t, z.copy(), tau.copy(), eta.copy()))
        tau = np.array([1e5 * np.sin(2 * np.pi * t / 500), 8e4 * np.sin(2 * np.pi * t / 700 + 1),
                        2e7 * np.sin(2 * np.pi * t / 900)])
        for _ in range(nsub):
            c, s = np.cos(eta[2]), np.sin(eta[2])
            rtb = np.array([c * B_TRUE[0] + s * B_TRUE[1], -s * B_TRUE[0] + c * B_TRUE[1], B_TRUE[2]])
            nu_dot = (-D * nu + tau + rtb) / M
            eta = eta + h * np.array([c * nu[0] - s * nu[1], s * nu[0] + c * nu[1], nu[2]])
            nu = nu + h * nu_dot
            p, w = p + h * w, w + h * (-w0**2 * p - 2 * ZETA * w0 * w) + np.sqrt(q * h) * rng.standard_normal(3)
    return rows


def to_csv(rows):
    out = io.StringIO()
    out.write("time_s,x_m,y_m,psi_deg,tau_x_N,tau_y_N,tau_n_Nm\n")
    for t, z, tau, _ in rows:
        out.write(f"{t:.3f},{z[0]:.6f},{z[1]:.6f},{np.rad2deg(z[2]):.6f},{tau[0]:.6g},{tau[1]:.6g},{tau[2]:.6g}\n")
    return out.getvalue()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--hf-core")
    ap.add_argument("--emulator", default="", help="e.g. 'qemu-aarch64-static -L /' (cross builds)")
    ap.add_argument("--vessel", default="config/vessels/shuttle_tanker.toml")
    ap.add_argument("--csv")
    ap.add_argument("--seconds", type=float, default=3600.0)
    a = ap.parse_args()
    dt = 0.1
    rows = simulate(int(a.seconds / dt), dt)
    text = to_csv(rows)
    if a.csv:
        with open(a.csv, "w") as f:
            f.write(text)
    if not a.hf_core:
        return 0
    res = subprocess.run(shlex.split(a.emulator) + [a.hf_core, "estimate", "--vessel", a.vessel, "--dt", str(dt),
                          "--meas-std", "0.3,0.3,0.5", "--wave-std", "0.5,0.5,0.5"],
                         input=text, capture_output=True, text=True, check=True)
    est = list(csv.DictReader(io.StringIO(res.stdout)))
    assert len(est) == len(rows), (len(est), len(rows))
    k0 = int(300 / dt)
    true = np.array([r[3] for r in rows])[k0:]
    meas = np.array([r[1] for r in rows])[k0:]
    lf = np.array([[float(e["x_m"]), float(e["y_m"]), np.deg2rad(float(e["psi_deg"]))] for e in est])[k0:]
    wrap = lambda a: (a + np.pi) % (2 * np.pi) - np.pi
    err_lf = lf - true
    err_raw = meas - true
    err_lf[:, 2] = wrap(err_lf[:, 2])
    err_raw[:, 2] = wrap(err_raw[:, 2])
    rms_lf = np.sqrt(np.mean(err_lf**2, axis=0))
    rms_raw = np.sqrt(np.mean(err_raw**2, axis=0))
    ok = True
    for j, name in enumerate(["x", "y", "psi"]):
        ratio = rms_lf[j] / rms_raw[j]
        ok &= ratio <= 0.3
        print(f"{name}: LF rms error {rms_lf[j]:.4g}, raw rms deviation {rms_raw[j]:.4g}, ratio {ratio:.3f}")
    b = [float(est[-1][k]) for k in ("bias_x_N", "bias_y_N", "bias_n_Nm")]
    print(f"bias at the end: {b[0]:.4g} N, {b[1]:.4g} N, {b[2]:.4g} N m (true {B_TRUE[0]:.4g}, {B_TRUE[1]:.4g}, {B_TRUE[2]:.4g})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
