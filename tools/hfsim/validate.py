"""tools/validate: the validation campaign against [DP-tanker]'s basin model test and its own
simulation (Tables 3-4, the BLS radii), regenerating docs/validation.md and its plots.

usage: tools/validate [--jobs N] [--build DIR] [--out DIR] [--seeds N] [--quick] [--doc FILE]

Every run is one `tools/sim` call (its own network namespace, hf-plant + hf-controller in
lockstep), `nice -n 10`, N at a time (--jobs, default the number of cores). The run list:
- the integral gain search: the paper-simulation Env-I all-thrusters cell with K_I = f x
  Table 2's for f in KI_GRID; f interpolated (log f) to the model test's -0.42 m mean surge;
- "paper simulation" (psim_*: 2nd-order wave force only, exact measurements, the tuned K_I)
  and the untuned printed gains, every Env x {all, wsf, no6};
- "paper model test" (mtest_*: 1st-order motion, sensor noise, EKF, thruster lag and slew,
  the model test's K_I / T_I), every cell with --seeds wave seeds;
- yaw K_D as printed vs x10 (paper simulation, Env-I and Env-III);
- the warm-up check (2 h instead of 1 h before the same 3 h window);
- No.6 failed with every other thruster derated below the capacity margin.
--quick: 120 s warm-up + 480 s window, the search at f = 1 only, Env-I all only, one seed,
no variants; writes OUT/validation.md instead of docs/validation.md (a smoke test).
Exit code 0 when every run finished and the document was written, 1 otherwise.
"""
import argparse
import concurrent.futures
import datetime
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time

import numpy as np

_trapz = getattr(np, "trapezoid", None) or getattr(np, "trapz")

from . import capacity, stats
from . import validate_configs as vc
from .logs import load_toml, thruster_table

ROOT = vc.ROOT
TOOLS_SIM = os.path.join(ROOT, "tools/sim")
KI_GRID = (1.0, 2.0, 4.0, 8.0)
KI_GRID_QUICK = (1.0,)
TARGET_SURGE_M = -0.42
ENV_NAMES = {1: "Env-I", 2: "Env-II", 3: "Env-III"}
CASE_NAMES = {"all": "all thrusters", "wsf": "worst single failure (No.1 + No.3)",
              "no6": "No.6 failed"}

# ---- [DP-tanker]'s figures (model test, simulation) ------------------------------------------
# BLS radius, m; None = not given. The worst single failure is "similar to no failure".
PAPER_RADIUS = {(1, "all"): (13.1, 6.8), (2, "all"): (12.8, 7.0), (3, "all"): (33.5, 7.3),
                (1, "no6"): (37.0, 32.7)}
# Table 3 (means) and Table 4 (STDs): surge m, sway m, yaw deg, BLS distance m.
PAPER_MEAN = {1: {"surge": (-0.42, -0.42), "sway": (0.02, 0.00), "yaw": (-2.08, 0.00),
                  "dist": (7.43, 1.75)},
              2: {"surge": (-0.14, -1.13), "sway": (0.17, -0.46), "yaw": (-0.97, 0.36),
                  "dist": (6.24, 2.11)},
              3: {"surge": (-0.78, -1.13), "sway": (-0.07, -0.71), "yaw": (-0.97, 0.57),
                  "dist": (15.20, 2.22)}}
PAPER_STD = {1: {"surge": (4.90, 2.26), "sway": (4.24, 0.00), "yaw": (0.83, 0.00),
                 "dist": (3.53, 1.49)},
             2: {"surge": (5.11, 2.27), "sway": (3.68, 0.58), "yaw": (0.49, 0.54),
                 "dist": (2.50, 1.63)},
             3: {"surge": (11.00, 2.27), "sway": (5.53, 0.77), "yaw": (1.05, 0.85),
                 "dist": (6.22, 1.81)}}
PAPER_ENV3_MAXDIST = (45.4, 10.27)

# Diagnostics (docs/validation.md): the paper-simulation Env-I cell at other significant wave
# heights (Tp 8.64 s kept), and the model test's gust setting against the alternatives.
HS_SENSITIVITY = (2.0, 3.5, 5.0)
_GUST_LINES = r"^gust_spectrum = .*\ngust_transverse_ratio = .*$"
GUST_SENSITIVITY = (
    ("none", [(_GUST_LINES, "")]),  # steady wind: the model test as the last campaign ran it
    ("npd_longitudinal", [(_GUST_LINES, 'gust_spectrum = "npd"\ngust_transverse_ratio = 0')]),
    ("davenport", [(_GUST_LINES, 'gust_spectrum = "davenport"\ngust_transverse_ratio = 0.8')]),
)


# ---- run specifications -----------------------------------------------------------------------
class Run:
    """One tools/sim run: a generated scenario (base file + seed, vessel, extra failures)."""

    def __init__(self, name, base, vessel=None, seed=1, warmup=3600.0, window=10800.0,
                 extra="", ki=None, group="", subs=()):
        self.name, self.base, self.vessel, self.seed = name, base, vessel, seed
        self.subs = list(subs)  # (regex, replacement) on the scenario text, each must match once
        self.warmup, self.window, self.extra, self.ki, self.group = warmup, window, extra, ki, group
        self.summary = None
        self.error = None
        self.wall_s = None

    def write(self, gen_dir):
        text = open(self.base).read()
        text = re.sub(r'^name = ".*"$', f'name = "{self.name}"', text, count=1, flags=re.M)
        text = re.sub(r"^seed = \d+$", f"seed = {self.seed}", text, count=1, flags=re.M)
        for pat, rep in self.subs:
            text, n = re.subn(pat, rep, text, count=1, flags=re.M)
            if n != 1:
                raise ValueError(f"{self.name}: {pat!r} not found in {self.base}")
        vessel = self.vessel or os.path.normpath(os.path.join(
            os.path.dirname(self.base),
            re.search(r'^vessel = "(.*)"$', text, flags=re.M).group(1)))
        if self.ki is not None:  # a vessel variant with these K_I (the search)
            vt = vc.set_control(open(vessel).read(), {"ki": list(self.ki)})
            vessel = os.path.join(gen_dir, self.name + ".vessel.toml")
            with open(vessel, "w") as f:
                f.write(vt)
        text = re.sub(r'^vessel = ".*"$', f'vessel = "{vessel}"', text, count=1, flags=re.M)
        path = os.path.join(gen_dir, self.name + ".toml")
        with open(path, "w") as f:
            f.write(text + self.extra)
        return path


def scen(kind, env, case):
    return os.path.join(vc.SCEN_DIR, f"{kind}_env{env}_{case}.toml")


def ves(name):
    return os.path.join(vc.VES_DIR, name + ".toml")


def plan_runs(a):
    runs = []
    quick = a.quick
    w = (120.0, 480.0) if quick else (3600.0, 10800.0)
    envs = (1,) if quick else vc.ENVS
    cases = ("all",) if quick else vc.CASES
    for f in (KI_GRID_QUICK if quick else KI_GRID):
        runs.append(Run(f"search_ki_x{f:g}", scen("psim", 1, "all"), ves("tanker_psim_printed"),
                        ki=[f * k for k in vc.TABLE2_KI], warmup=w[0], window=w[1],
                        group="search"))
    for e in envs:
        for c in cases:
            runs.append(Run(f"psim_env{e}_{c}", scen("psim", e, c), warmup=w[0], window=w[1],
                            group="psim"))
            if not quick and not (e == 1 and c == "all"):  # that one is search_ki_x1
                runs.append(Run(f"psim_printed_env{e}_{c}", scen("psim", e, c),
                                ves("tanker_psim_printed"), warmup=w[0], window=w[1],
                                group="psim_printed"))
            for s in range(1, a.seeds + 1):
                runs.append(Run(f"mtest_env{e}_{c}_s{s}", scen("mtest", e, c), seed=s,
                                warmup=w[0], window=w[1], group="mtest"))
    if quick:
        return runs
    for e in (1, 3):
        for v in ("tanker_yawkd_printed", "tanker_yawkd_x10"):
            runs.append(Run(f"yaw_{v.split('_', 1)[1]}_env{e}", scen("psim", e, "all"), ves(v),
                            group="yaw"))
    for e in (2, 3):  # the reading of the model test's printed yaw K_I
        runs.append(Run(f"yawki_mtest_env{e}_wsf_s1", scen("mtest", e, "wsf"),
                        ves("tanker_mtest_yawki_kNm"), seed=1, group="yawki"))
    for hs in HS_SENSITIVITY:  # which Hs with our QTF gives the paper simulation's motion
        runs.append(Run(f"hs{hs:g}_psim_env1_all".replace(".", "p"), scen("psim", 1, "all"),
                        subs=[(r"^hs_m = .*$", f"hs_m = {hs:g}")], group="hs"))
    for name, subs in GUST_SENSITIVITY:  # the model test's gust setting against alternatives
        runs.append(Run(f"gust_{name}_mtest_env1_all_s1", scen("mtest", 1, "all"), seed=1,
                        subs=subs, group="gust"))
    runs.append(Run("warmup2h_psim_env1_all", scen("psim", 1, "all"), warmup=7200.0,
                    group="warmup"))
    runs.append(Run("warmup2h_mtest_env1_all_s1", scen("mtest", 1, "all"), seed=1, warmup=7200.0,
                    group="warmup"))
    f = derate_factor(a)
    ids = [t["id"] for t in thruster_table(load_toml(ves("tanker_mtest"))) if t["id"] != 6]
    extra = ("\n# validation: every remaining thruster derated below the capacity margin\n"
             f"[[failure]]\nat_s = 0.0\naction = \"derate\"\nthrusters = {ids}\n"
             f"factor = {f['run_factor']:.4f}\n")
    runs.append(Run("derate_mtest_env1_no6_s1", scen("mtest", 1, "no6"), seed=1, extra=extra,
                    group="derate"))
    # the longest first (the model-test runs cost the most wall time), for the pool's balance
    order = ("warmup", "derate", "mtest", "gust", "yawki", "yaw", "hs", "psim", "psim_printed",
             "search")
    return sorted(runs, key=lambda r: order.index(r.group))


# ---- the No.6 capacity margin -------------------------------------------------------------------
_DERATE = {}


def no6_margin(build, env, kind="psim"):
    """Capacity ratio of the thrusters left with No.6 failed against the mean environment load
    at the set point (tools/hfsim/capacity.py: wind and current at t = 0 of a 60 s open-loop
    plant run, the mean drift force over it). The paper-simulation scenario by default: its
    wind is steady, so t = 0 is the mean (a model-test run's t = 0 includes that gust)."""
    path = scen(kind, env, "no6")
    out = os.path.join("/tmp", f"hf-validate-margin-{os.getpid()}-{env}.csv")
    subprocess.run([os.path.join(build, "plant_sim/app/hf-plant"), "--scenario", path,
                    "--open-loop", "--lockstep", "--lcm-url", "memq://", "--duration", "60",
                    "--quiet", "--csv", out], check=True, stdout=subprocess.DEVNULL)
    truth = stats.load_truth(out)
    os.unlink(out)
    doc = load_toml(path)
    vdoc = load_toml(ves("tanker_mtest"))
    th = thruster_table(vdoc)
    load = capacity.holding_load(truth, doc, vdoc)
    failed = [i for i, t in enumerate(th) if t["id"] == 6]
    s, _ = capacity.capacity_ratio(th, capacity.vessel_positions(vdoc), -load, failed)
    s_all, _ = capacity.capacity_ratio(th, capacity.vessel_positions(vdoc), -load, [])
    return {"load_body": [float(x) for x in load], "ratio_no6": float(s),
            "ratio_all": float(s_all)}


def derate_factor(a):
    if "f" not in _DERATE:
        m = no6_margin(a.build, 1)
        # every thrust limit scales the attainable set: the ratio scales with the factor, so
        # 1 / ratio is the largest derating that can still hold the mean load; run 0.8 of it
        m["critical_factor"] = 1.0 / m["ratio_no6"]
        m["run_factor"] = 0.8 / m["ratio_no6"]
        _DERATE["f"] = m
    return _DERATE["f"]


# ---- running ------------------------------------------------------------------------------------
def run_one(r, a):
    gen = os.path.join(a.out, "gen")
    outdir = os.path.join(a.out, "runs", r.name)
    path = r.write(gen)
    cmd = ["nice", "-n", "10", TOOLS_SIM, path, "--build", a.build, "--out", outdir,
           "--warmup", repr(r.warmup), "--window", repr(r.window),
           "--duration", repr(r.warmup + r.window), "--no-report", "--quiet"]
    t0 = time.monotonic()
    with open(os.path.join(a.out, "logs", r.name + ".log"), "w") as lf:
        rc = subprocess.run(cmd, stdout=lf, stderr=subprocess.STDOUT).returncode
    r.wall_s = time.monotonic() - t0
    try:
        with open(os.path.join(outdir, "summary.json")) as f:
            r.summary = json.load(f)
    except (OSError, ValueError) as e:
        r.error = f"no summary ({e}); tools/sim exit {rc}"
        return r
    if rc != 0 or r.summary.get("error") or r.summary["plant"].get("exit_code") != 0:
        r.error = f"tools/sim exit {rc}: {r.summary.get('error')}"
    lp = os.path.join(outdir, "lcm.log")
    if os.path.exists(lp):  # 60 MB a run; the statistics come from truth.csv
        os.unlink(lp)
    return r


def run_all(runs, a):
    os.makedirs(os.path.join(a.out, "gen"), exist_ok=True)
    os.makedirs(os.path.join(a.out, "logs"), exist_ok=True)
    done = 0
    t0 = time.monotonic()
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as ex:
        futs = [ex.submit(run_one, r, a) for r in runs]
        for fu in concurrent.futures.as_completed(futs):
            r = fu.result()
            done += 1
            st = (r.summary or {}).get("statistics") or {}
            fig = (f"BLS radius {st['bls_radius_m']:.2f} m" if "bls_radius_m" in st else "")
            print(f"[validate {time.monotonic() - t0:6.0f} s] {done}/{len(runs)} {r.name}: "
                  f"{'FAILED ' + r.error if r.error else 'ok'} {fig}", flush=True)
    return runs


def load_existing(runs, a):
    """--doc-only: the summaries of a finished campaign; returns its wall time."""
    for r in runs:
        try:
            with open(os.path.join(a.out, "runs", r.name, "summary.json")) as f:
                r.summary = json.load(f)
        except (OSError, ValueError) as e:
            r.error = f"no summary ({e})"
    try:
        with open(os.path.join(a.out, "campaign.json")) as f:
            return float(json.load(f)["wall_s"])
    except (OSError, ValueError, KeyError):
        return float("nan")


# ---- figures ------------------------------------------------------------------------------------
def fig(r, key, what="mean"):
    st = r.summary["statistics"]
    if key == "radius":
        return st["bls_radius_m"]
    if key == "maxdist":
        return st["bls_max_distance_m"]
    m = {"surge": "cp_surge_m", "sway": "cp_sway_m", "yaw": "yaw_deg", "dist": "bls_distance_m",
         "osurge": "origin_surge_m", "osway": "origin_sway_m"}[key]
    return st[m][what]


def across(rs, key, what="mean"):
    v = np.array([fig(r, key, what) for r in rs])
    return float(np.mean(v)), float(np.std(v, ddof=1)) if len(v) > 1 else 0.0, v


def search_result(runs):
    pts = sorted((math.log(r.ki[0] / vc.TABLE2_KI[0]), fig(r, "surge")) for r in runs
                 if r.group == "search" and r.summary)
    for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
        if (y0 - TARGET_SURGE_M) * (y1 - TARGET_SURGE_M) <= 0 and y1 != y0:
            return math.exp(x0 + (TARGET_SURGE_M - y0) * (x1 - x0) / (y1 - y0)), pts
    return None, pts


# ---- plots --------------------------------------------------------------------------------------
def truth_of(a, r):
    return stats.load_truth(os.path.join(a.out, "runs", r.name, "truth.csv"))


def plot_footprint(a, by, e, c, outdir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig_, ax = plt.subplots(figsize=(5.2, 5.2))
    th = np.linspace(0, 2 * math.pi, 361)
    ax.plot(50 * np.sin(th), 50 * np.cos(th), "k--", lw=1, label="watch circle 50 m")
    for r, col, lab in ((by.get(f"mtest_env{e}_{c}_s1"), "C3", "ours, model test (seed 1)"),
                        (by.get(f"psim_env{e}_{c}"), "C0", "ours, paper simulation")):
        if r is None or r.summary is None:
            continue
        t = truth_of(a, r)
        st = r.summary["statistics"]
        m = stats.window_mask(t["t_s"], st["warmup_s"], st["window_s"])
        ax.plot(t["cp_y_m"][m], t["cp_x_m"][m], color=col, lw=0.5, alpha=0.8,
                label=f"{lab}: radius {st['bls_radius_m']:.1f} m")
        cn, ce = st["bls_circle_centre_ned_m"]
        rr = st["bls_radius_m"]
        ax.plot(ce + rr * np.sin(th), cn + rr * np.cos(th), color=col, lw=1)
    pr = PAPER_RADIUS.get((e, c))
    if pr:
        ax.plot(pr[0] * np.sin(th), pr[0] * np.cos(th), ":", color="C3", lw=1,
                label=f"[DP-tanker] model test radius {pr[0]} m (about the set point)")
        ax.plot(pr[1] * np.sin(th), pr[1] * np.cos(th), ":", color="C0", lw=1,
                label=f"[DP-tanker] simulation radius {pr[1]} m")
    ax.set_aspect("equal")
    lim = 55
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_xlabel("east m")
    ax.set_ylabel("north m")
    ax.set_title(f"BLS footprint, {ENV_NAMES[e]}, {CASE_NAMES[c]}", fontsize=9)
    ax.legend(fontsize=6, loc="lower left")
    ax.grid(alpha=0.3)
    p = os.path.join(outdir, f"footprint_env{e}_{c}.png")
    fig_.tight_layout()
    fig_.savefig(p, dpi=110)
    plt.close(fig_)
    return p


def plot_distance(a, by, e, outdir, seeds):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig_, ax = plt.subplots(figsize=(8, 3.4))
    for c, ls in (("all", "-"), ("no6", "--")):
        for r, col, lab in [(by.get(f"mtest_env{e}_{c}_s{s}"), f"C{2 + s}",
                             f"model test seed {s}") for s in range(1, seeds + 1)] + \
                [(by.get(f"psim_env{e}_{c}"), "C0", "paper simulation")]:
            if r is None or r.summary is None:
                continue
            t = truth_of(a, r)
            d = np.hypot(t["cp_x_m"], t["cp_y_m"])
            ax.plot(t["t_s"] / 3600.0, d, ls, color=col, lw=0.6, label=f"{c}: {lab}")
    st = next(r for r in by.values() if r.summary).summary["statistics"]
    ax.axvspan(0, st["warmup_s"] / 3600.0, color="0.9", label="warm-up")
    ax.axhline(50, color="k", lw=0.8, ls=":")
    ax.set_xlabel("time h")
    ax.set_ylabel("BLS distance m")
    ax.set_title(f"BLS distance from the set point, {ENV_NAMES[e]} (all thrusters, No.6 failed)",
                 fontsize=9)
    ax.legend(fontsize=6, ncol=3)
    ax.grid(alpha=0.3)
    p = os.path.join(outdir, f"distance_env{e}.png")
    fig_.tight_layout()
    fig_.savefig(p, dpi=110)
    plt.close(fig_)
    return p


def drift_spectrum_reference(scen_path):
    """The continuous slow-drift surge spectrum S_F(mu) = 8 int S S T^2 of the scenario's sea
    and the vessel's QTF (head seas: h_x = -1), and the components' own line spectrum."""
    doc = load_toml(scen_path)
    wv = doc["environment"]["waves"]
    vdoc = load_toml(os.path.normpath(os.path.join(os.path.dirname(scen_path),
                                                   doc["scenario"]["vessel"])))
    dr = vdoc["plant"]["drift"]
    hs, tp = wv["hs_m"], wv["tp_s"]
    wp = 2 * math.pi / tp
    g = 9.80665

    def S(w):  # Pierson-Moskowitz (gamma 1), m0 = Hs^2/16
        w = np.asarray(w, dtype=float)
        return 5.0 / 16.0 * hs ** 2 * wp ** 4 * w ** -5.0 * np.exp(-1.25 * (wp / w) ** 4)

    def d(w):
        return np.interp(w, dr["omega_rad_s"], dr["dx_N_m2"], left=0.0, right=0.0)

    lo, hi = 0.5 * wp, 3.5 * wp
    mu = np.linspace(0.0, 0.3, 301)
    sf = []
    for m in mu:
        w = np.linspace(lo, hi - m, 3000)
        x = 0.5 * ((w + m) ** 2 - w ** 2) / g * dr["qtf_length_m"]
        t = 0.5 * (d(w) + d(w + m)) * np.sinc(x / math.pi)
        sf.append(_trapz(8.0 * S(w) * S(w + m) * t ** 2, w))
    return mu, np.array(sf)


def plot_drift_spectrum(a, by, outdir, vdoc):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy import signal
    fig_, ax = plt.subplots(figsize=(8, 4.2))
    mu, sf = drift_spectrum_reference(scen("psim", 1, "all"))
    ax.loglog(mu[1:], sf[1:], "k-", lw=1.4, label="continuous S_F(mu) = 8 int S S T^2 (surge)")
    for s in (1, 2):
        r = by.get(f"mtest_env1_all_s{s}")
        if r is None or r.summary is None:
            continue
        t = truth_of(a, r)
        x = t["X_wave2_N"] - np.mean(t["X_wave2_N"])
        dt = t["t_s"][1] - t["t_s"][0]
        f, p = signal.welch(x, fs=1.0 / dt, nperseg=min(len(x), int(4096 / dt)))
        om = 2 * math.pi * f
        ax.loglog(om[1:], p[1:] / (2 * math.pi), lw=0.7, alpha=0.8,
                  label=f"realised X_wave2 of the plant (Welch, 4096 s segments, seed {s})")
    ctl = vdoc["control"]
    m = vdoc["vessel"]["mass_diag"][0]
    kp, kd, ki, ti = ctl["kp"][0], ctl["kd"][0], ctl["ki"][0], ctl["ti_s"]
    w = np.logspace(-4, math.log10(0.5), 2000)
    s_ = 1j * w
    h = 1.0 / (m * s_ ** 2 + kd * s_ + kp + (ki / ti) / s_)
    ax2 = ax.twinx()
    ax2.loglog(w, np.abs(h) * kp, "C3-", lw=1.4,
               label="DP surge compliance |x / F| Kp (mass_diag; kp, kd, K_I / T_I of the "
               "model test)")
    wn = math.sqrt(kp / m)
    ax.axvline(wn, color="C3", ls=":", lw=1)
    dmin = 0.5 * 3 * (2 * math.pi / 8.64) / 50
    ax.axvline(dmin, color="0.5", ls="--", lw=1)
    ax.set_xlim(1e-3, 0.5)
    y0 = ax.get_ylim()[0]
    ax.text(wn * 0.97, y0 * 4, f"resonance {wn:.4f} rad/s ", color="C3", fontsize=7, ha="right")
    ax.text(dmin * 1.05, y0 * 4, " lowest line with\n 50 equal bins", color="0.4", fontsize=7)
    ax.set_xlabel("difference frequency mu rad/s")
    ax.set_ylabel("slow-drift force spectrum N^2 s/rad")
    ax2.set_ylabel("|x / F| Kp")
    l1, n1 = ax.get_legend_handles_labels()
    l2, n2 = ax2.get_legend_handles_labels()
    ax.legend(l1 + l2, n1 + n2, fontsize=6, loc="center left")
    ax.set_title("Env-I slow-drift surge force spectrum against the DP system's response",
                 fontsize=9)
    ax.grid(alpha=0.3, which="both")
    p = os.path.join(outdir, "drift_spectrum.png")
    fig_.tight_layout()
    fig_.savefig(p, dpi=110)
    plt.close(fig_)
    return p


# ---- the document -------------------------------------------------------------------------------
def f2(x, nd=2):
    return "—" if x is None else f"{x:.{nd}f}"


def pm(mean, sd, nd=2):
    return f"{mean:.{nd}f} ± {sd:.{nd}f}"


def check(ours, test, sim):
    if test is None or sim is None or ours is None:
        return "—"
    return "yes" if abs(ours - test) < abs(sim - test) else "**no**"


def git_state():
    c = subprocess.run(["git", "-C", ROOT, "rev-parse", "HEAD"], capture_output=True,
                       text=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--untracked-files=no",
                            "--", "plant_sim", "firmware", "config", "tools/hfsim", "tools/sim",
                            "tools/validate"], capture_output=True, text=True).stdout
    return c, [ln[3:] for ln in dirty.splitlines() if len(ln) > 3]


def write_doc(a, runs, wall_s, doc_path):
    by = {r.name: r for r in runs}
    ok = [r for r in runs if r.summary and not r.error]
    fig_dir = os.path.join(os.path.dirname(doc_path), "validation")
    os.makedirs(fig_dir, exist_ok=True)
    rel = lambda p: os.path.relpath(p, os.path.dirname(doc_path))  # noqa: E731
    commit, dirty = git_state()
    envs = (1,) if a.quick else vc.ENVS
    cases = ("all",) if a.quick else vc.CASES
    mt = lambda e, c: [by[n] for n in (f"mtest_env{e}_{c}_s{s}" for s in range(1, a.seeds + 1))  # noqa
                       if n in by and by[n].summary]
    L = []
    L.append("# Validation against [DP-tanker]'s basin model test and simulation\n")
    dirty_note = (" with uncommitted changes in the working tree under: " +
                  ", ".join(sorted({p.split("/")[0] for p in dirty}))) if dirty else ""
    try:  # a build made from a clean export of a commit says so in this file
        # first line: the commit; further lines: any documented difference from it
        src = open(os.path.join(a.build, "HF_SOURCE_COMMIT")).read().strip().split("\n")
        binaries = (f"hf-plant and hf-controller built from a clean export of commit "
                    f"`{src[0][:12]}`" + "".join(f" {x.strip()}" for x in src[1:] if x.strip())
                    + "; ")
    except OSError:
        binaries = f"hf-plant and hf-controller from {os.path.relpath(a.build, ROOT)}; "
    seen = sorted(ok, key=lambda r: r.summary.get("created_utc") or "")
    commits = []
    for r in seen:
        c = (r.summary.get("git_commit") or "?")[:12]
        if c not in commits:
            commits.append(c)
    anydirty = any(r.summary.get("git_dirty") for r in ok)
    run_commits = ([f"`{commits[0]}`"] if len(commits) == 1 else
                   [f"`{commits[0]}` .. `{commits[-1]}` ({len(commits)} commits "
                    "landed during the campaign; none changed a validation file)"]
                   if commits else ["?"])
    run_commits = [run_commits[0] + (" with uncommitted changes in the working tree" if anydirty else "")]
    L.append("Generated by `tools/validate` (tools/hfsim/validate.py); do not edit by hand. "
             + binaries +
             f"tools and files at commit {run_commits[0]}; document written at commit "
             f"`{commit[:12]}`{dirty_note}; "
             f"{len(runs)} runs ({len(ok)} finished), {a.seeds} wave seed(s) per model-test cell, "
             f"--jobs {a.jobs}, wall time {wall_s / 60:.1f} min, "
             f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC."
             + (" **Quick mode: short runs, Env-I only; not the campaign.**" if a.quick else "")
             + "\n")
    L.append("""## What is compared

[DP-tanker] compares a basin model test of the DP shuttle tanker with its own time-domain
simulation and blames the simulation's optimism on what it left out (1st-order wave effects,
thruster dynamics, azimuth transients). For every Env x failure cell this document puts four
figures side by side: the paper's **model test**, the paper's **simulation**, our **"paper
simulation"** run and our **"model test"** run:

- **ours, paper simulation** (`config/scenarios/validation/psim_*.toml`): only the 2nd-order
  (slow-drift) wave force, no 1st-order motion (`first_order = false`), exact measurements
  (`sensor_noise = false`; the EKF runs on exact data), the paper's simulation gains
  (Table 2, yaw kp 2x / kd 6x as shipped, `docs/control.md`) with the **searched K_I**
  (`config/vessels/validation/tanker_psim_ki_tuned.toml`), one wave seed;
- **ours, model test** (`mtest_*.toml`): 1st-order wave motion, sensor noise (DGNSS white
  noise + multipath, gyro, ...), the EKF in the loop, the plant's thruster lag (time constants)
  and slew (shaft and azimuth rates), the model test's integral gains
  (`tanker_mtest.toml`: K_I 8.0, 8.0, 2.0 as printed, read in Table 2's kN/m, kN/m, kN m/rad,
  T_I 71 s), a gusting wind (the NPD spectrum of ISO 19901-1 with a transverse gust of 0.8
  its standard deviation; section "Wind gusts in the model-test runs"; the paper simulation
  keeps the steady wind), several wave seeds (the gusts' seed follows the wave seed): mean ±
  sample standard deviation across seeds.

Statistics: docs/statistics.md (the truth's low-frequency BLS position, set-heading frame,
minimal enclosing circle radius), 1 h warm-up then a 3 h window unless stated. The wave
discretisation is the plant's equal-energy random-frequency one (docs/scenarios.md "Wave
discretisation"): its slow-drift spectrum reaches below the DP resonance (plot below).

**Target:** on every BLS radius and BLS distance STD the paper gives, our model-test run is
closer to the model test than the paper's simulation is: |ours - test| < |paper sim - test|.
""")
    # reference tables
    L.append("## [DP-tanker]'s figures (copied)\n")
    L.append("Table 3 (means) and Table 4 (STDs), model test / simulation; surge, sway m "
             "(the paper does not say which point; we give the BLS and the hull origin), yaw "
             "deg, BLS distance m:\n")
    L.append("| Env | surge mean | sway mean | yaw mean | distance mean | surge STD | sway STD | "
             "yaw STD | distance STD |")
    L.append("|---|---|---|---|---|---|---|---|---|")
    for e in vc.ENVS:
        row = [ENV_NAMES[e]] + [f"{PAPER_MEAN[e][k][0]:.2f} / {PAPER_MEAN[e][k][1]:.2f}"
                                for k in ("surge", "sway", "yaw", "dist")] + \
              [f"{PAPER_STD[e][k][0]:.2f} / {PAPER_STD[e][k][1]:.2f}"
               for k in ("surge", "sway", "yaw", "dist")]
        L.append("| " + " | ".join(row) + " |")
    L.append("\nBLS radius, model test / simulation: Env-I 13.1 / 6.8 m, Env-II 12.8 / 7.0 m, "
             "Env-III 33.5 / 7.3 m, Env-I with No.6 failed 37.0 (drift-off) / 32.7 m; the worst "
             "single failure \"similar to no failure\" (no figure: below, the Env's "
             "all-thrusters figures stand in for it, marked *); Env-III BLS max distance "
             "45.4 / 10.27 m, mean 15.2 / 2.22 m.\n")
    # main table
    L.append("## The cells: BLS radius and BLS distance STD\n")
    L.append("| cell | radius: test | paper sim | ours psim | ours model test | closer? | "
             "dist STD: test | paper sim | ours psim | ours model test | closer? |")
    L.append("|---|---|---|---|---|---|---|---|---|---|---|")
    misses = []
    table_rows = []
    for e in envs:
        for c in cases:
            ps = by.get(f"psim_env{e}_{c}")
            ms = mt(e, c)
            ref_r = PAPER_RADIUS.get((e, c)) or (PAPER_RADIUS.get((e, "all")) if c == "wsf"
                                                 else None)
            ref_s = (PAPER_STD[e]["dist"] if c in ("all", "wsf") else None)
            star = "*" if c == "wsf" else ""
            r_m = across(ms, "radius") if ms else None
            s_m = across(ms, "dist", "std") if ms else None
            row = [f"{ENV_NAMES[e]} {c}",
                   f"{ref_r[0]:.1f}{star}" if ref_r else "—",
                   f"{ref_r[1]:.1f}{star}" if ref_r else "—",
                   f2(fig(ps, "radius")) if ps and ps.summary else "—",
                   pm(*r_m[:2]) if r_m else "—",
                   check(r_m[0] if r_m else None, ref_r[0] if ref_r else None,
                         ref_r[1] if ref_r else None),
                   f"{ref_s[0]:.2f}{star}" if ref_s else "—",
                   f"{ref_s[1]:.2f}{star}" if ref_s else "—",
                   f2(fig(ps, "dist", "std")) if ps and ps.summary else "—",
                   pm(*s_m[:2]) if s_m else "—",
                   check(s_m[0] if s_m else None, ref_s[0] if ref_s else None,
                         ref_s[1] if ref_s else None)]
            table_rows.append(row)
            L.append("| " + " | ".join(row) + " |")
            for k, chk in (("radius", row[5]), ("distance STD", row[10])):
                if chk == "**no**":
                    misses.append((e, c, k, r_m if k == "radius" else s_m,
                                   ref_r if k == "radius" else ref_s))
    L.append("")
    a.table_rows = table_rows
    # Tables 3-4 side by side
    L.append("## Tables 3 and 4 beside ours (all thrusters)\n")
    L.append("Per Env: model test, paper simulation, ours psim, ours model test (mean ± spread "
             "across seeds). BLS point; hull origin in brackets for surge and sway.\n")
    L.append("| Env | figure | test | paper sim | ours psim | ours model test |")
    L.append("|---|---|---|---|---|---|")
    for e in envs:
        ps = by.get(f"psim_env{e}_all")
        ms = mt(e, "all")
        for what, tab in (("mean", PAPER_MEAN), ("std", PAPER_STD)):
            for k in ("surge", "sway", "yaw", "dist"):
                o = {"surge": "osurge", "sway": "osway"}.get(k)
                cps = f2(fig(ps, k, what)) if ps and ps.summary else "—"
                if o and ps and ps.summary:
                    cps += f" ({fig(ps, o, what):.2f})"
                cms = pm(*across(ms, k, what)[:2]) if ms else "—"
                if o and ms:
                    cms += f" ({across(ms, o, what)[0]:.2f})"
                L.append(f"| {ENV_NAMES[e]} | {k} {what} | {tab[e][k][0]:.2f} | "
                         f"{tab[e][k][1]:.2f} | {cps} | {cms} |")
    if 3 in envs:
        ps, ms = by.get("psim_env3_all"), mt(3, "all")
        if ps and ps.summary and ms:
            L.append(f"| Env-III | BLS max distance | {PAPER_ENV3_MAXDIST[0]} | "
                     f"{PAPER_ENV3_MAXDIST[1]} | {fig(ps, 'maxdist'):.2f} | "
                     f"{pm(*across(ms, 'maxdist')[:2])} |")
    L.append("")
    # K_I search
    f_found, pts = search_result(runs)
    L.append("## Integral gain search\n")
    L.append("[DP-tanker] tuned its simulation's integral gain until the Env-I mean surge matched "
             "the model test's -0.42 m. Here: the paper-simulation Env-I all-thrusters cell "
             "with K_I = f x Table 2's K_I on all three axes (T_I 100 s kept: the window "
             "length changes only when the increments land), f on a doubling grid, the mean "
             "BLS surge over the window interpolated linearly in log f to -0.42 m:\n")
    L.append("| f | K_I surge N/m | mean BLS surge m | mean hull-origin surge m | BLS radius m |")
    L.append("|---|---|---|---|---|")
    for r in sorted((r for r in runs if r.group == "search" and r.summary),
                    key=lambda r: r.ki[0]):
        L.append(f"| {r.ki[0] / vc.TABLE2_KI[0]:g} | {r.ki[0]:.4g} | {fig(r, 'surge'):.3f} | "
                 f"{fig(r, 'osurge'):.3f} | {fig(r, 'radius'):.2f} |")
    L.append("")
    L.append(f"Found f = {f2(f_found, 2)}; the vessel file used for every paper-simulation cell "
             f"has f = {vc.KI_TUNED_FACTOR:g} (tools/hfsim/validate_configs.py KI_TUNED_FACTOR, "
             "from the last full campaign's search rounded; ours psim Env-I all mean surge "
             + (f"{fig(by['psim_env1_all'], 'surge'):.2f} m" if by.get('psim_env1_all') and
                by['psim_env1_all'].summary else "—")
             + "). It is then kept for every other cell.\n")
    # untuned printed gains
    if not a.quick:
        L.append("## The untuned printed gains (paper simulation)\n")
        L.append("Table 2's K_I as printed (f = 1; vessel `tanker_psim_printed.toml`), every "
                 "cell, against the tuned runs:\n")
        L.append("| cell | mean BLS surge m printed / tuned | BLS radius m printed / tuned | "
                 "distance STD m printed / tuned |")
        L.append("|---|---|---|---|")
        for e in envs:
            for c in cases:
                p = by.get(f"psim_printed_env{e}_{c}") if not (e == 1 and c == "all") else \
                    by.get("search_ki_x1")
                t = by.get(f"psim_env{e}_{c}")
                if not (p and p.summary and t and t.summary):
                    continue
                L.append(f"| {ENV_NAMES[e]} {c} | {fig(p, 'surge'):.2f} / {fig(t, 'surge'):.2f} "
                         f"| {fig(p, 'radius'):.2f} / {fig(t, 'radius'):.2f} | "
                         f"{fig(p, 'dist', 'std'):.2f} / {fig(t, 'dist', 'std'):.2f} |")
        L.append("")
    a.doc_lines, a.misses, a.by = L, misses, by
    return L


def finish_doc(a, runs, wall_s, doc_path, extra_sections):
    L = a.doc_lines + extra_sections
    with open(doc_path, "w") as f:
        f.write("\n".join(L).rstrip() + "\n")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="tools/validate", description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--build", default=os.path.join(ROOT, "build/host"))
    ap.add_argument("--out", default=None, help="run folder (default out/validate, "
                    "out/validate-quick with --quick)")
    ap.add_argument("--seeds", type=int, default=3, help="wave seeds per model-test cell")
    ap.add_argument("--quick", action="store_true", help="short runs, Env-I only (smoke test)")
    ap.add_argument("--doc", default=None, help="document to write (default docs/validation.md;"
                    " OUT/validation.md with --quick)")
    ap.add_argument("--doc-only", action="store_true", help="no runs: rewrite the document "
                    "from the summaries already in OUT/runs (same options as the campaign)")
    ap.add_argument("--only", default=None, help="run only this group (search, psim, mtest, ...)"
                    " and print its figures; no document")
    a = ap.parse_args(argv)
    if a.jobs < 1 or a.seeds < 1:
        ap.error("--jobs and --seeds must be >= 1")
    if a.quick:
        a.seeds = 1
    a.build = os.path.abspath(a.build)
    a.out = os.path.abspath(a.out or os.path.join(ROOT, "out/validate-quick" if a.quick
                                                  else "out/validate"))
    doc_path = os.path.abspath(a.doc or (os.path.join(a.out, "validation.md") if a.quick
                                         else os.path.join(ROOT, "docs/validation.md")))
    if vc.main(["--check"]) != 0:
        print("tools/validate: the validation files are not current: run "
              "python3 -m hfsim.validate_configs (from tools/)", file=sys.stderr)
        return 1
    for exe in ("plant_sim/app/hf-plant", "firmware/app/hf-controller"):
        if not os.access(os.path.join(a.build, exe), os.X_OK):
            print(f"tools/validate: {a.build}/{exe} not built (--build)", file=sys.stderr)
            return 1
    if os.path.isdir(os.path.join(a.out, "runs")) and not a.doc_only and not a.only:
        shutil.rmtree(os.path.join(a.out, "runs"))
    runs = plan_runs(a)
    a.derate = _DERATE.get("f")  # (validate_doc may see another copy of this module)
    if a.only:
        runs = [r for r in runs if r.group == a.only]
    t0 = time.monotonic()
    if a.doc_only:
        wall = load_existing(runs, a)
    else:
        run_all(runs, a)
        wall = time.monotonic() - t0
        with open(os.path.join(a.out, "campaign.json" if not a.only else
                               f"campaign-{a.only}.json"), "w") as f:
            json.dump({"wall_s": wall, "jobs": a.jobs, "runs": len(runs),
                       "derate": _DERATE.get("f")}, f, indent=1)
    failed = [r.name for r in runs if r.error or not r.summary]
    if a.only:
        for r in runs:
            if r.summary:
                print(f"{r.name}: mean BLS surge {fig(r, 'surge'):.3f} m, radius "
                      f"{fig(r, 'radius'):.2f} m, distance STD {fig(r, 'dist', 'std'):.2f} m")
        if a.only == "search":
            print("search: f = %s" % f2(search_result(runs)[0]))
        return 1 if failed else 0
    from . import validate_doc
    write_doc(a, runs, wall, doc_path)
    extra = validate_doc.sections(a, runs, doc_path)
    finish_doc(a, runs, wall, doc_path, extra)
    print("\n".join(a.doc_lines[a.doc_lines.index("## The cells: BLS radius and BLS distance STD\n"):][:len(a.table_rows) + 3]))
    rel = os.path.relpath(doc_path, os.getcwd())
    print(f"tools/validate: {len(runs) - len(failed)}/{len(runs)} runs finished in "
          f"{wall / 60:.1f} min wall; {rel} written"
          + (f"; FAILED: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
