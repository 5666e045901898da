"""The second half of docs/validation.md (tools/hfsim/validate.py writes the tables): the plots,
the yaw K_D question, the warm-up check, the No.6 capacity margin, the misses and what the
plant leaves out."""
import math
import os

import numpy as np

_trapz = getattr(np, "trapezoid", None) or getattr(np, "trapz")

from . import validate as V
from . import validate_configs as vc
from .logs import load_toml


def _steady_ratio(by, e, c, fallback=None):
    """The capacity ratio against the mean load at the set point, from the paper-simulation run
    of the cell (steady wind: a model-test run's t = 0 load includes that instant's gust)."""
    r = by.get(f"psim_env{e}_{c}")
    if r and r.summary:
        return r.summary["statistics"]["holding"]["capacity_ratio"]
    return fallback.summary["statistics"]["holding"]["capacity_ratio"] if fallback else None


def _rel(doc_path, p):
    return os.path.relpath(p, os.path.dirname(doc_path))


def sections(a, runs, doc_path):
    by = a.by
    L = []
    fig_dir = os.path.join(os.path.dirname(doc_path), "validation")
    os.makedirs(fig_dir, exist_ok=True)
    envs = (1,) if a.quick else vc.ENVS
    cases = ("all",) if a.quick else vc.CASES

    # ---- drift spectrum ------------------------------------------------------------------------
    L.append("## The slow-drift spectrum against the DP system's response\n")
    try:
        p = V.plot_drift_spectrum(a, by, fig_dir, load_toml(V.ves("tanker_mtest")))
        L.append(f"![drift spectrum]({_rel(doc_path, p)})\n")
    except (OSError, KeyError, ValueError, StopIteration) as e:
        L.append(f"(plot failed: {type(e).__name__}: {e})\n")
    L.append("The realised surge drift force (`X_wave2_N` of the Env-I model-test runs, "
             "Welch) follows the continuous spectrum 8 int S S T^2 of the same sea and QTF down "
             "to the lowest difference frequencies, below the DP surge resonance "
             "sqrt(kp / m) = 0.016 rad/s (red dotted); the grey dashed line is where 50 equal "
             "bins would have stopped. The red curve is the DP system's surge compliance "
             "|x / F| Kp (mass, kp, kd, K_I / T_I): the part of the drift spectrum it "
             "amplifies lies at and below the resonance. `tests/plant/test_plant_wave_spectrum` "
             "asserts it (docs/scenarios.md).\n")
    wv = load_toml(V.scen("psim", 1, "all"))["environment"]["waves"]
    mu, sf = V.drift_spectrum_reference(V.scen("psim", 1, "all"))
    var = _trapz(sf, mu)
    a.drift_std_kN = math.sqrt(var) / 1e3
    L.append(f"At Hs {wv['hs_m']} m the slow-drift force is small: its standard deviation is "
             f"{math.sqrt(var) / 1e3:.1f} kN (the continuous spectrum's integral) against a mean "
             "wind + current load of about 300 kN, so in our runs the slow drift moves the "
             "tanker little: the model-test runs' motion comes from the gusting wind (section "
             "\"Wind gusts in the model-test runs\") and from the measurement noise through the "
             "EKF and the 1st-order motion in the measurements.\n")

    # what the paper's simulation implies: its surge STD 2.26 m came from the slow drift
    # alone; the linear response of the DP surge loop to our drift spectrum gives ours
    vdoc = load_toml(V.ves("tanker_psim_ki_tuned"))
    ctl = vdoc["control"]
    mass = vdoc["vessel"]["mass_diag"][0]
    s_ = 1j * np.maximum(mu, 1e-6)
    h = 1.0 / (mass * s_ ** 2 + ctl["kd"][0] * s_ + ctl["kp"][0] + ctl["ki"][0] / ctl["ti_s"] / s_)
    sx = math.sqrt(_trapz(sf * np.abs(h) ** 2, mu))
    k = V.PAPER_STD[1]["surge"][1] / sx
    L.append(f"The linear surge loop (mass_diag, the tuned gains) driven by this spectrum gives "
             f"a surge STD of {sx:.3f} m; the paper's simulation, with the slow-drift force "
             f"alone, shows {V.PAPER_STD[1]['surge'][1]} m in Env-I. Its slow-drift force must "
             f"have been about {k:.0f}x ours in standard deviation ({k * k:.0f}x in spectrum), "
             f"as from a sea of Hs {0.5 * math.sqrt(k):.1f} m with our QTF (the force scales "
             "with Hs^2) or a QTF that much larger than our constructed one (at Hs 0.5 m a "
             "wall-sided hull's drift force is a few kN), or its simulation had another "
             "slowly varying load it does not name (a gusting wind would do it). This is the "
             "largest single reason why our paper-simulation column is calmer than the "
             "paper's. The next two sections test both readings: the Hs, and the QTF.\n")
    a.implied_drift_factor = k
    if not a.quick:
        L += _hs_sensitivity(a, by)
        L += _qtf_check(a)

    # ---- footprints and distance ---------------------------------------------------------------
    L.append("## Footprints and BLS distance\n")
    for e in envs:
        row = []
        for c in cases:
            try:
                p = V.plot_footprint(a, by, e, c, fig_dir)
                row.append(f"![footprint {e} {c}]({_rel(doc_path, p)})")
            except (OSError, KeyError, ValueError) as ex:
                row.append(f"(footprint failed: {ex})")
        L.append(" ".join(row) + "\n")
    for e in envs:
        try:
            p = V.plot_distance(a, by, e, fig_dir, a.seeds)
            L.append(f"![distance {e}]({_rel(doc_path, p)})\n")
        except (OSError, KeyError, ValueError, StopIteration) as ex:
            L.append(f"(distance plot failed: {ex})\n")
    L.append("Footprints: the BLS over the 3 h window (model test seed 1 and paper simulation) "
             "with each run's minimal enclosing circle, the 50 m watch circle and, dotted, "
             "the paper's radii drawn about the set point for scale (the paper gives no "
             "centre).\n")

    if a.quick:
        return L + _misses(a)

    L += _gust_section(a, by)

    # ---- yaw K_D ---------------------------------------------------------------------------------
    L.append("## Yaw K_D: as printed or x10?\n")
    L.append("Table 2's yaw gains (kp 3.5e8 N m/rad) with kd as printed (3.1e9 N m s/rad, yaw "
             "damping ratio about 0.07 on this plant) and x10 (3.1e10, about 0.7), tuned K_I, "
             "paper simulation. The paper's simulation shows yaw STD 0.00 deg (Env-I), 0.54 "
             "(Env-II) and 0.85 (Env-III) with a BLS radius of 6.8-7.3 m:\n")
    L.append("| Env | yaw kd | yaw STD deg | yaw max abs deg | BLS radius m | sway STD m |")
    L.append("|---|---|---|---|---|---|")
    for e in (1, 3):
        for v, lab in (("yawkd_printed", "3.1e9 (printed)"), ("yawkd_x10", "3.1e10 (x10)")):
            r = by.get(f"yaw_{v}_env{e}")
            if r and r.summary:
                st = r.summary["statistics"]
                L.append(f"| {V.ENV_NAMES[e]} | {lab} | {st['yaw_deg']['std']:.3f} | "
                         f"{st['yaw_deg']['max_abs']:.2f} | {st['bls_radius_m']:.2f} | "
                         f"{st['cp_sway_m']['std']:.2f} |")
        r = by.get(f"psim_env{e}_all")
        if r and r.summary:
            st = r.summary["statistics"]
            L.append(f"| {V.ENV_NAMES[e]} | 1.86e10 with kp 7.0e8 (shipped) | "
                     f"{st['yaw_deg']['std']:.3f} | {st['yaw_deg']['max_abs']:.2f} | "
                     f"{st['bls_radius_m']:.2f} | {st['cp_sway_m']['std']:.2f} |")
    L.append("")
    L.append(_yaw_verdict(by))

    # ---- warm-up ---------------------------------------------------------------------------------
    L.append("## The integral time constant and the warm-up\n")
    m = load_toml(V.ves("tanker_psim_printed"))
    kp, ki, ti = m["control"]["kp"][0], m["control"]["ki"][0], m["control"]["ti_s"]
    tau_pr = kp * ti / ki
    tau_tu = tau_pr / vc.KI_TUNED_FACTOR
    mm = load_toml(V.ves("tanker_mtest"))["control"]
    tau_mt = mm["kp"][0] * mm["ti_s"] / mm["ki"][0]
    L.append(f"The windowed integral adds (K_I / T_I) int e dt every T_I, so its time constant "
             f"against the proportional term is Kp T_I / K_I: {tau_pr:.0f} s with Table 2's "
             f"printed K_I, {tau_tu:.0f} s with the tuned K_I (f = {vc.KI_TUNED_FACTOR:g}), "
             f"{tau_mt:.0f} s with the model test's. The runs start with the BLS on its set point "
             "and F_I = 0 (the controller has no initial F_I setting), so the integral is "
             "still taking over the mean load during the window: with the printed and the "
             "tuned K_I the **mean** offsets are transients of the protocol (1 h warm-up, "
             "3 h window), which is exactly why [DP-tanker] could tune its mean surge with "
             "K_I. What the target compares (radius, STDs) must not depend on it: the same "
             "cells with a 2 h warm-up before the same 3 h window:\n")
    L.append("| run | warm-up | mean BLS surge m | surge STD m | distance STD m | BLS radius m |")
    L.append("|---|---|---|---|---|---|")
    for base, other in (("psim_env1_all", "warmup2h_psim_env1_all"),
                        ("mtest_env1_all_s1", "warmup2h_mtest_env1_all_s1")):
        for n, w in ((base, "1 h"), (other, "2 h")):
            r = by.get(n)
            if r and r.summary:
                L.append(f"| {base} | {w} | {V.fig(r, 'surge'):.2f} | "
                         f"{V.fig(r, 'surge', 'std'):.2f} | {V.fig(r, 'dist', 'std'):.2f} | "
                         f"{V.fig(r, 'radius'):.2f} |")
    L.append("")
    L.append(_warmup_verdict(by))

    # ---- the model test's yaw K_I ------------------------------------------------------------
    L.append("## The model test's yaw K_I: 2.0 in which unit?\n")
    L.append("The model test's integral gains are printed as K_I 8.0, 8.0, 2.0 (T_I 71 s). Read "
             "in Table 2's units (kN/m, kN/m, kN m/rad), the yaw value is 1/1800 of the "
             "simulation's 3.6e3 kN m/rad: its time constant kp T_I / K_I is years, so the "
             "heading keeps the PD's static error. `tanker_mtest.toml` uses that reading (as "
             "printed); `tanker_mtest_yawki_kNm.toml` reads it as 2.0e3 kN m/rad. The worst "
             "single failure leaves the least margin, so it shows the difference (seed 1):\n")
    L.append("| cell | yaw K_I N m/rad | mean yaw deg | BLS radius m | BLS max distance m | "
             "capacity ratio at the set point (mean load) | inside 50 m |")
    L.append("|---|---|---|---|---|---|---|")
    for e in (2, 3):
        for n, lab in ((f"mtest_env{e}_wsf_s1", "2.0e3 (as printed, kN m/rad)"),
                       (f"yawki_mtest_env{e}_wsf_s1", "2.0e6 (2.0e3 kN m/rad)")):
            r = by.get(n)
            if r and r.summary:
                st = r.summary["statistics"]
                L.append(f"| {V.ENV_NAMES[e]} wsf | {lab} | {st['yaw_deg']['mean']:.2f} | "
                         f"{st['bls_radius_m']:.1f} | {st['bls_max_distance_m']:.1f} | "
                         f"{_steady_ratio(by, e, 'wsf', r):.3f} | "
                         f"{'yes' if st['inside_watch_circle'] else '**no: drift-off**'} |")
    L.append("")
    yk = [by.get(f"yawki_mtest_env{e}_wsf_s1") for e in (2, 3)]
    yk = [r for r in yk if r and r.summary]
    still = [r for r in yk if not r.summary["statistics"]["inside_watch_circle"]]
    if yk and still:
        L.append("Both readings drift off: the yaw K_I is not the cause. With No.1 and No.3 "
                 "lost, the bow keeps only the No.2 tunnel (300 kN, at its limit throughout) "
                 "and the rudder at its 35 deg limit against the beam component of the Env-II "
                 "and Env-III current: the capacity ratio at the set point is "
                 + ", ".join(f"{_steady_ratio(by, int(r.name.split('_')[2][3:]), 'wsf', r):.3f} "
                             f"({V.ENV_NAMES[int(r.name.split('_')[2][3:])]})" for r in yk)
                 + " (tools/hfsim/capacity.py: at most 1, no margin for any dynamics; below 1 "
                 "it cannot hold even the mean load), and the BLS drifts "
                 "sideways with the heading kept (the closed-loop tests document the same "
                 "outcome for the shipped gains). [DP-tanker]'s worst single failure was "
                 "\"similar to no failure\": its bow had more lateral thrust than our assumed "
                 "ratings give.\n")
    elif yk:
        L.append("The kN m/rad reading holds station where the printed one drifts off: the "
                 "printed value leaves the heading's static error, and a few degrees turn more "
                 "of the current onto the beam than the thrusters left can hold.\n")

    # ---- No.6 ------------------------------------------------------------------------------------
    L.append("## No.6 failed: the capacity margin and the derating that drifts off\n")
    d = getattr(a, "derate", None)
    if d:
        ld = d["load_body"]
        L.append(f"Mean environment load at the set point in Env-I (tools/hfsim/capacity.py "
                 f"`holding_load`: wind and current at rest, the mean drift force): X "
                 f"{ld[0] / 1e3:.0f} kN, Y {ld[1] / 1e3:.0f} kN, N {ld[2] / 1e6:.1f} MN m. "
                 f"Capacity ratio (largest s with -s x load attainable, `capacity_ratio`): "
                 f"**{d['ratio_no6']:.2f} with No.6 failed** ({d['ratio_all']:.2f} with all "
                 "thrusters): the two azimuths (350 kN forward each) and the tunnels hold the "
                 "load with margin, under our assumed ratings, so our No.6 cells hold station "
                 "where the basin's drifted off. Since every limit scales the attainable set, "
                 f"derating every remaining thruster to {d['critical_factor']:.2f} of its rating "
                 "leaves exactly the mean load (ratio 1); any gust of slow drift or transient "
                 f"then pushes it off. The run at {d['run_factor']:.2f} (0.8 of that):\n")
        r = by.get("derate_mtest_env1_no6_s1")
        r0 = V.across(V_mt(by, 1, "no6", a.seeds), "radius") if V_mt(by, 1, "no6", a.seeds) \
            else None
        if r and r.summary:
            st = r.summary["statistics"]
            L.append("| run | BLS radius m | BLS max distance m | inside 50 m |")
            L.append("|---|---|---|---|")
            if r0:
                L.append(f"| model test, No.6 failed | {V.pm(*r0[:2])} | "
                         f"{V.pm(*V.across(V_mt(by, 1, 'no6', a.seeds), 'maxdist')[:2])} | yes |")
            L.append(f"| model test, No.6 failed, others derated to {d['run_factor']:.2f} | "
                     f"{st['bls_radius_m']:.1f} | {st['bls_max_distance_m']:.1f} | "
                     f"{'yes' if st['inside_watch_circle'] else '**no: drift-off**'} |")
            L.append("")
    L.append("The paper's model test drifted off with No.6 failed (radius 37.0 m) and its "
             "simulation nearly did (32.7 m): its real thrusters had much less margin than our "
             "assumed ratings (its thruster figure is lost). We do not tune the result: the "
             "table above says how far below the rating the thrusters would have to be.\n")
    return L + _misses(a)


RHO_W, G = 1025.0, 9.80665


def _window(a, r, cols):
    """The window's samples of some truth.csv columns of run r."""
    t = V.truth_of(a, r)
    st = r.summary["statistics"]
    m = V.stats.window_mask(t["t_s"], st["warmup_s"], st["window_s"])
    return {c: np.asarray(t[c])[m] for c in cols}


def _loglog_at(xs, ys, y0):
    """x where the log-log interpolation of (xs, ys) (increasing) reaches y0; None outside."""
    for (x0, y0_), (x1, y1) in zip(zip(xs, ys), list(zip(xs, ys))[1:]):
        if min(y0_, y1) <= y0 <= max(y0_, y1) and y1 != y0_ and y0_ > 0 and y1 > 0:
            f = (math.log(y0) - math.log(y0_)) / (math.log(y1) - math.log(y0_))
            return math.exp(math.log(x0) + f * (math.log(x1) - math.log(x0)))
    return None


def _hs_sensitivity(a, by):
    L = ["## Which Hs: the paper simulation's Env-I cell at other sea states\n"]
    rows = [(0.5, by.get("psim_env1_all"))] + [
        (hs, by.get(f"hs{hs:g}_psim_env1_all".replace(".", "p"))) for hs in V.HS_SENSITIVITY]
    rows = [(hs, r) for hs, r in rows if r and r.summary]
    L.append("Our paper-simulation Env-I all-thrusters cell (2nd-order force only, steady wind, "
             "exact measurements, the tuned K_I) with the significant wave height changed and "
             "everything else kept (Tp 8.64 s, gamma 1, N = 50, wave seed 1). Paper "
             f"simulation: surge STD {V.PAPER_STD[1]['surge'][1]} m, BLS radius "
             f"{V.PAPER_RADIUS[(1, 'all')][1]} m, distance STD {V.PAPER_STD[1]['dist'][1]} m, "
             f"distance mean {V.PAPER_MEAN[1]['dist'][1]} m:\n")
    L.append("| Hs m | X_wave2 mean kN | X_wave2 STD kN | surge STD m | BLS radius m | "
             "distance mean m | distance STD m | Tp / sqrt(Hs) |")
    L.append("|---|---|---|---|---|---|---|---|")
    pts = {"surge": [], "radius": [], "dist": []}
    for hs, r in rows:
        st = r.summary["statistics"]
        try:
            w = _window(a, r, ["X_wave2_N"])["X_wave2_N"]
            xm, xs = f"{np.mean(w) / 1e3:.1f}", f"{np.std(w) / 1e3:.1f}"
        except (OSError, KeyError, ValueError):
            xm = xs = "—"
        L.append(f"| {hs:g} | {xm} | {xs} | {st['cp_surge_m']['std']:.2f} | "
                 f"{st['bls_radius_m']:.2f} | {st['bls_distance_m']['mean']:.2f} | "
                 f"{st['bls_distance_m']['std']:.2f} | {8.64 / math.sqrt(hs):.1f} |")
        pts["surge"].append((hs, st["cp_surge_m"]["std"]))
        pts["radius"].append((hs, st["bls_radius_m"]))
        pts["dist"].append((hs, st["bls_distance_m"]["std"]))
    L.append("")
    need = {}
    for k, target in (("surge", V.PAPER_STD[1]["surge"][1]),
                      ("radius", V.PAPER_RADIUS[(1, "all")][1]),
                      ("dist", V.PAPER_STD[1]["dist"][1])):
        xs_, ys_ = zip(*pts[k]) if pts[k] else ((), ())
        need[k] = _loglog_at(list(xs_), list(ys_), target)
    # a fetch-limited wind sea (JONSWAP, Hasselmann et al. 1973):
    #   g Hs / U^2 = 1.6e-3 (g X / U^2)^(1/2),  g Tp / U = 0.286 (g X / U^2)^(1/3)
    u, tp = 21.0, 8.64
    xi = (G * tp / u / 0.286) ** 3
    hs_ws = 1.6e-3 * math.sqrt(xi) * u * u / G
    a.hs_wind_sea = hs_ws
    fmt = lambda x: "beyond the range run" if x is None else f"{x:.1f} m"  # noqa: E731
    L.append(f"With our QTF the paper simulation's surge STD ({V.PAPER_STD[1]['surge'][1]} m) "
             f"is reached at Hs {fmt(need['surge'])}, its BLS radius "
             f"({V.PAPER_RADIUS[(1, 'all')][1]} m) at Hs {fmt(need['radius'])} and its "
             f"distance STD ({V.PAPER_STD[1]['dist'][1]} m) at Hs {fmt(need['dist'])} "
             "(log-log interpolation in the table). The stated Hs 0.5 m does not go with the "
             "stated wind and period:\n")
    L.append(f"- A sea raised by a 21 m/s wind with a peak period of 8.64 s is a fetch-limited "
             f"JONSWAP sea (Hasselmann et al. 1973: g Hs / U^2 = 1.6e-3 (g X / U^2)^(1/2), "
             f"g Tp / U = 0.286 (g X / U^2)^(1/3)): fetch {xi * u * u / G / 1e3:.0f} km and "
             f"**Hs {hs_ws:.1f} m**; fully developed (Pierson-Moskowitz) it would be about "
             "11 m at Tp 16 s.")
    L.append("- DNV-RP-C205 gives the JONSWAP form for 3.6 < Tp / sqrt(Hs) < 5 (s, m): Tp "
             f"8.64 s means Hs {(tp / 5) ** 2:.1f}-{(tp / 3.6) ** 2:.1f} m; Hs 0.5 m has Tp / "
             f"sqrt(Hs) = {tp / math.sqrt(0.5):.1f}, a swell's steepness, not a wind sea's.")
    L.append("- At Hs 0.5 m the drift force (a few kN) is 1 % of the 300 kN wind + current "
             "load; the slow drift scales with Hs^2, so the sea that goes with the wind gives "
             f"{(hs_ws / 0.5) ** 2:.0f}x the force.\n")
    L.append("Either the paper's simulation ran a sea much higher than the Hs it prints (or its "
             "QTF is much larger than ours, next section), or its motion came from a load it "
             "does not name. We keep the stated Hs 0.5 m in every cell (it is what the basin "
             "ran) and report this as the reason our paper-simulation column is calmer than "
             "the paper's.\n")
    a.hs_needed = need if need.get("surge") else None
    return L


def _qtf_check(a):
    """The plant's mean drift coefficient against Faltinsen's wall-sided asymptote with the
    Fujii-Takahashi reflection factor (an independent textbook estimate)."""
    from scipy import special
    L = ["## The constructed QTF against a textbook estimate of the mean drift\n"]
    vdoc = load_toml(V.ves("tanker_mtest"))
    B, T, Lpp = vdoc["vessel"]["beam_m"], vdoc["vessel"]["draft_m"], vdoc["vessel"]["length_m"]
    dr = vdoc["plant"]["drift"]
    om = np.asarray(dr["omega_rad_s"], float)
    d_plant = np.asarray(dr["dx_N_m2"], float)
    k = om ** 2 / G

    def ft_alpha(w):  # Fujii & Takahashi (1975): reflection of a wall-sided hull of draft T
        kt = np.asarray(w) ** 2 / G * T
        i1, k1 = special.i1(kt), special.k1(kt)
        return np.pi ** 2 * i1 ** 2 / (np.pi ** 2 * i1 ** 2 + k1 ** 2)

    def d_ref(w, bf):  # 1/2 rho g B B_f alpha_T per unit amplitude^2
        return 0.5 * RHO_W * G * B * bf * ft_alpha(w)

    wv = load_toml(V.scen("psim", 1, "all"))["environment"]["waves"]
    tp = wv["tp_s"]
    wp = 2 * math.pi / tp

    def pm(w, hs):
        return 5.0 / 16.0 * hs ** 2 * wp ** 4 * w ** -5.0 * np.exp(-1.25 * (wp / w) ** 4)

    w = np.linspace(0.5 * wp, 3.5 * wp, 4000)
    mean = lambda d, hs: 2.0 * _trapz(pm(w, hs) * d, w)  # noqa: E731  F = 2 int S d dw
    dp = np.interp(w, om, d_plant)
    L.append("The plant's head-sea mean drift coefficient `[plant.drift] dx_N_m2` is the "
             "short-wave asymptote of a wall-sided hull with an elliptic bow (Faltinsen 1990, "
             "ch. 5: 1/2 rho g B B_f with bluntness B_f = 2/3, i.e. rho g B / 3) times the "
             "plant's own reflection factor x^4 / (1 + x^4), x = omega / 0.75 rad/s. An "
             "independent textbook estimate of the same quantity is the Fujii-Takahashi "
             "(1975) reflection factor alpha_T = pi^2 I1(kT)^2 / (pi^2 I1(kT)^2 + K1(kT)^2) "
             "(modified Bessel functions, k = omega^2 / g, draft T = "
             f"{T:g} m) on the same asymptote, with B_f = 2/3 and, for a full tanker bow, "
             "B_f = 0.9:\n")
    L.append("| omega rad/s | lambda / L | plant d N/m^2 | F-T, B_f 2/3 | F-T, B_f 0.9 | "
             "plant / F-T (2/3) |")
    L.append("|---|---|---|---|---|---|")
    for wi in (0.4, 0.5, 0.6, 0.7, wp, 0.9, 1.1, 1.5, 2.0, 3.0):
        dpl = float(np.interp(wi, om, d_plant))
        r1, r2 = float(d_ref(wi, 2 / 3)), float(d_ref(wi, 0.9))
        lam = 2 * math.pi * G / wi ** 2
        L.append(f"| {wi:.3f}{' (peak)' if wi == wp else ''} | {lam / Lpp:.2f} | {dpl:.0f} | "
                 f"{r1:.0f} | {r2:.0f} | {dpl / r1:.2f} |")
    L.append("")
    rows = []
    for hs in (0.5, round(getattr(a, "hs_wind_sea", 3.8), 1)):
        rows.append((hs, mean(dp, hs), mean(d_ref(w, 2 / 3), hs), mean(d_ref(w, 0.9), hs)))
    L.append("The mean surge drift force 2 int S(omega) d(omega) d omega of the Env-I sea "
             "(Pierson-Moskowitz, Tp 8.64 s, the plant's band 0.5-3.5 omega_p):\n")
    L.append("| Hs m | plant kN | F-T, B_f 2/3 kN | F-T, B_f 0.9 kN |")
    L.append("|---|---|---|---|")
    for hs, m1, m2, m3 in rows:
        L.append(f"| {hs:g} | {m1 / 1e3:.2f} | {m2 / 1e3:.2f} | {m3 / 1e3:.2f} |")
    L.append("")
    q = rows[0][1] / rows[0][2]
    L.append(f"Ours is {q:.2f}x the Fujii-Takahashi estimate at Hs 0.5 m (ours reflects less "
             "near the peak, more in longer waves) and within a factor "
             f"{rows[0][3] / rows[0][1]:.1f} of the full-bow variant. Neither estimate has "
             "the motion-induced part (added resistance of a heaving and pitching ship, "
             "largest near lambda / L = 1, omega = 0.47 rad/s here, where the sea at Tp "
             "8.64 s has little energy), which a diffraction code would add. The "
             "slow-drift force's spectrum scales with the square of the same coefficients "
             "(Newman's approximation), so a QTF of the textbook size changes our slow-drift "
             "STD by tens of percent, not by the factor "
             f"{getattr(a, 'implied_drift_factor', float('nan')):.0f} the paper's simulation "
             "implies: "
             + ("**the constructed QTF is plausible, and not the reason for the "
                "paper-simulation gap.**" if 1 / 3 < q < 3 else
                "**the constructed QTF's mean is off the textbook estimate by more than a "
                "factor 3: treat the slow-drift columns with that uncertainty.**")
             + f" (At the sea that goes with the wind, Hs {getattr(a, 'hs_wind_sea', 3.8):.1f}"
             f" m, the mean drift alone would be {rows[1][1] / 1e3:.0f} kN, comparable to the "
             "wind load.)\n")
    return L


def _gust_section(a, by):
    L = ["## Wind gusts in the model-test runs\n"]
    g = vc.MTEST_GUST
    L.append(f"Every model-test cell has the gusting wind `gust_spectrum = \"{g['gust_spectrum']}\"`, "
             f"`gust_transverse_ratio = {g['gust_transverse_ratio']:g}` "
             "(docs/plant-model.md \"Wind gusts\"): the NPD spectrum of ISO 19901-1 for the "
             "1-hour mean of 21 m/s at 10 m (turbulence intensity 0.123 over 1/3600 .. 0.5 Hz) "
             "and a transverse gust of 0.8 times its standard deviation, IEC 61400-1's "
             "lateral-to-longitudinal ratio, which turns the wind by 5.5 deg (std). It is the "
             "standard parameterisation, not a value fitted to the basin. The paper "
             "simulation keeps the steady wind: [DP-tanker]'s simulation names no gusts, and "
             "its Env-I sway and yaw STDs of 0.00 (Table 4) are what a steady collinear wind "
             "gives; a transverse gust would have moved them. Sensitivity, Env-I all "
             "thrusters, wave seed 1, the model-test setting otherwise:\n")
    L.append("| wind | X_wind STD kN | Y_wind STD kN | N_wind STD MN m | surge STD m | sway STD m "
             "| yaw STD deg | BLS radius m | distance STD m |")
    L.append("|---|---|---|---|---|---|---|---|---|")
    rows = (("steady (as the last campaign)", "gust_none_mtest_env1_all_s1"),
            ("NPD, longitudinal only", "gust_npd_longitudinal_mtest_env1_all_s1"),
            ("**NPD + transverse 0.8 (the model-test cells)**", "mtest_env1_all_s1"),
            ("Davenport + transverse 0.8", "gust_davenport_mtest_env1_all_s1"))
    for lab, name in rows:
        r = by.get(name)
        if not (r and r.summary):
            continue
        st = r.summary["statistics"]
        try:
            w = _window(a, r, ["X_wind_N", "Y_wind_N", "N_wind_Nm"])
            ws = (f"{np.std(w['X_wind_N']) / 1e3:.1f} | {np.std(w['Y_wind_N']) / 1e3:.1f} | "
                  f"{np.std(w['N_wind_Nm']) / 1e6:.2f}")
            if name == "mtest_env1_all_s1":
                a.gust_loads = {"x_kN": np.std(w["X_wind_N"]) / 1e3,
                                "y_kN": np.std(w["Y_wind_N"]) / 1e3,
                                "n_MNm": np.std(w["N_wind_Nm"]) / 1e6}
        except (OSError, KeyError, ValueError):
            ws = "— | — | —"
        L.append(f"| {lab} | {ws} | {st['cp_surge_m']['std']:.2f} | "
                 f"{st['cp_sway_m']['std']:.2f} | {st['yaw_deg']['std']:.2f} | "
                 f"{st['bls_radius_m']:.2f} | {st['bls_distance_m']['std']:.2f} |")
    L.append("")
    r0, r1 = by.get("gust_none_mtest_env1_all_s1"), by.get("mtest_env1_all_s1")
    change = ""
    if r0 and r0.summary and r1 and r1.summary:
        s0, s1 = r0.summary["statistics"], r1.summary["statistics"]
        change = (f"With the gusts the seed-1 BLS radius grows from {s0['bls_radius_m']:.2f} to "
                  f"{s1['bls_radius_m']:.2f} m, the distance STD from "
                  f"{s0['bls_distance_m']['std']:.2f} to {s1['bls_distance_m']['std']:.2f} m, "
                  f"the surge STD from {s0['cp_surge_m']['std']:.2f} to "
                  f"{s1['cp_surge_m']['std']:.2f} m and the sway STD from "
                  f"{s0['cp_sway_m']['std']:.2f} to {s1['cp_sway_m']['std']:.2f} m. ")
    kp = load_toml(V.ves("tanker_mtest"))["control"]["kp"]
    L.append(f"Basin (Table 4, Env-I): surge STD {V.PAPER_STD[1]['surge'][0]} m, sway STD "
             f"{V.PAPER_STD[1]['sway'][0]} m, yaw STD {V.PAPER_STD[1]['yaw'][0]} deg, BLS "
             f"radius {V.PAPER_RADIUS[(1, 'all')][0]} m, distance STD "
             f"{V.PAPER_STD[1]['dist'][0]} m. " + change +
             "The gusts are the largest effect the plant adds and the transverse gust gives "
             "the collinear Env-I sway and yaw from the wind, but the DP loop rejects most of "
             "the gust load: the NPD spectrum has most of its energy above the DP bandwidth "
             "(the surge resonance sqrt(kp / m) = 0.016 rad/s = 0.0026 Hz, the spectrum's "
             "knee near 0.01 Hz), where the tanker's mass filters it, and the model test's "
             "integral (T_I 71 s) takes out the slowest part. A quasi-static response to the "
             f"whole {(a.__dict__.get('gust_loads') or {}).get('x_kN', 60):.0f} kN would be "
             f"F / kp = {(a.__dict__.get('gust_loads') or {}).get('x_kN', 60) * 1e3 / kp[0]:.1f}"
             " m; the basin's 4.9 m surge STD needs about four times the load. The Davenport "
             "spectrum (less energy at the lowest frequencies) moves the tanker less.\n")
    return L


def V_mt(by, e, c, seeds):
    return [by[n] for n in (f"mtest_env{e}_{c}_s{s}" for s in range(1, seeds + 1))
            if n in by and by[n].summary]


def _yaw_verdict(by):
    out = []
    for e, ref in ((1, 0.0), (3, 0.85)):
        p, x = by.get(f"yaw_yawkd_printed_env{e}"), by.get(f"yaw_yawkd_x10_env{e}")
        if not (p and p.summary and x and x.summary):
            continue
        sp = p.summary["statistics"]["yaw_deg"]["std"]
        sx = x.summary["statistics"]["yaw_deg"]["std"]
        rp, rx = V.fig(p, "radius"), V.fig(x, "radius")
        out.append(f"{V.ENV_NAMES[e]}: yaw STD {sp:.2f} deg (printed) vs {sx:.2f} deg (x10), "
                   f"BLS radius {rp:.1f} vs {rx:.1f} m (paper: yaw STD {ref:.2f} deg, radius "
                   f"{V.PAPER_RADIUS[(e, 'all')][1]} m).")
    if not out:
        return ""
    p3, x3 = by.get("yaw_yawkd_printed_env3"), by.get("yaw_yawkd_x10_env3")
    verdict = (" In Env-I the paper-simulation setting (collinear, exact measurements) excites "
               "no yaw at all, so it cannot show the instability the vessel file's comment "
               "reports for Table 2's yaw gains with sensor noise.")
    if p3 and p3.summary and x3 and x3.summary:
        sp = p3.summary["statistics"]["yaw_deg"]["std"]
        sx = x3.summary["statistics"]["yaw_deg"]["std"]
        if abs(sp - sx) < 0.1:
            verdict += (f" In Env-III the two give nearly the same yaw STD ({sp:.2f} vs "
                        f"{sx:.2f} deg against the paper's 0.85): the slow drift at Hs 0.5 m "
                        "hardly excites the yaw resonance, so the paper's figures do not "
                        "decide between them on this plant. The x10 value gives the smaller "
                        "footprint and the damping ratio a designer would choose (0.7); the "
                        "printed value's 0.07 would ring at the yaw natural period.")
        else:
            better = "x10" if abs(sx - 0.85) < abs(sp - 0.85) else "the printed value"
            verdict += (f" In Env-III the yaw STD is {sp:.2f} deg (printed) vs {sx:.2f} deg "
                        f"(x10) against the paper's 0.85: closer to **{better}**.")
    return " ".join(out) + verdict + "\n"


def _warmup_verdict(by):
    out = []
    for base, other in (("psim_env1_all", "warmup2h_psim_env1_all"),
                        ("mtest_env1_all_s1", "warmup2h_mtest_env1_all_s1")):
        r, o = by.get(base), by.get(other)
        if r and r.summary and o and o.summary:
            dr = V.fig(o, "radius") - V.fig(r, "radius")
            ds = V.fig(o, "dist", "std") - V.fig(r, "dist", "std")
            dm = V.fig(o, "surge") - V.fig(r, "surge")
            out.append(f"{base}: radius {dr:+.2f} m, distance STD {ds:+.2f} m, mean surge "
                       f"{dm:+.2f} m with the longer warm-up.")
    if not out:
        return ""
    return ("Changes: " + " ".join(out) + " The model-test runs (the target's column; their "
            "integral settles in 450 s, 8 time constants within the 1 h warm-up) do not depend "
            "on the warm-up. The paper-simulation runs' sub-metre footprint is mostly the "
            "integral still taking over the load (time constant 2700 s), so their radius "
            "shrinks with a longer warm-up by tenths of a metre: far less than the metres "
            "between our columns and the paper's, so no conclusion below depends on it. "
            "An initial F_I equal to the mean load would remove the transient; the "
            "controller has no such setting.\n")


def _misses(a):
    by = a.by
    L = ["## Where a cell misses the target, and why\n"]
    if not a.misses:
        L.append("Every cell with a paper figure meets the target.\n" if not a.quick else
                 "(quick mode: no conclusions)\n")
        return L + _not_covered()
    L.append("Cells where |ours - test| >= |paper sim - test|:\n")
    seen_calm = set()
    for e, c, k, ours, ref in a.misses:
        side = "calmer than" if ours[0] < ref[0] else "livelier than"
        why = ""
        d = getattr(a, "derate", None)
        cr = [r_ for r_ in V_mt(by, e, c, a.seeds)
              if not r_.summary["statistics"]["inside_watch_circle"]]
        if cr:
            why = (f": {len(cr)} of {a.seeds} seeds drift off sideways (capacity ratio "
                   f"{_steady_ratio(by, e, c, cr[0]):.3f} against the mean load at the set "
                   "point with the assumed ratings: No.2 and the rudder at their limits, see "
                   "\"The model test's yaw K_I\"); responsible: the assumed thruster ratings "
                   "(the paper's figure is lost). It would take more lateral thrust at the bow "
                   "than No.2's 300 kN, enough for a capacity ratio well above 1, for the cell "
                   "to hold station \"similar to no failure\" as the basin did")
        elif c == "no6" and d:
            why = (f": the basin drifted off; our thrusters hold the mean load with capacity "
                   f"ratio {d['ratio_no6']:.2f} under the assumed ratings (section above: "
                   f"below {d['critical_factor']:.2f} of the ratings it drifts off too); "
                   "responsible: the assumed thruster ratings; it would take the paper's own "
                   "(lost) ratings, or a thrust-loss model, to reproduce the drift-off")
        if not cr and ours[0] < ref[0] and not (c == "no6" and d):
            why += ("; responsible: as for the radius" if (e, c) in seen_calm else
                    _calm_why(a, by, e, c))
            seen_calm.add((e, c))
        L.append(f"- {V.ENV_NAMES[e]} {c}, {k}: ours {ours[0]:.2f} ± {ours[1]:.2f} m, test "
                 f"{ref[0]} m, paper sim {ref[1]} m ({side} the basin){why}")
    L.append("")
    r = by.get("mtest_env1_all_s1")
    fw = None
    if r and r.summary:
        try:
            t = V.truth_of(a, r)
            fw = abs(float(t["X_wind_N"][0]))
        except (OSError, KeyError, ValueError):
            fw = None
    vdoc = load_toml(V.ves("tanker_mtest"))
    kp = vdoc["control"]["kp"][0]
    need = kp * V.PAPER_STD[1]["surge"][0]
    L.append("Why ours is calmer than the basin, in numbers (Env-I):\n")
    zeta = vdoc["control"]["kd"][0] / (2 * math.sqrt(kp * vdoc["vessel"]["mass_diag"][0]))
    L.append(f"- The DP surge loop is well damped (damping ratio {zeta:.2f} with Table 2's kp, "
             f"kd), so a slowly varying force F moves the BLS by about F / Kp: the basin's "
             f"surge STD of {V.PAPER_STD[1]['surge'][0]} m needs a low-frequency force of "
             f"about Kp x 4.9 m = {need / 1e3:.0f} kN standard deviation, most of the "
             "300 kN mean load.")
    g = getattr(a, "gust_loads", None)
    L.append(f"- Our slow-drift force supplies {a.__dict__.get('drift_std_kN', float('nan')):.1f}"
             " kN of it at Hs 0.5 m (the QTF is plausible against the textbook estimate, "
             "section \"The constructed QTF\"), and the NPD gusts "
             + (f"{g['x_kN']:.0f} kN in surge ({g['y_kN']:.0f} kN in sway, {g['n_MNm']:.1f} "
                "MN m in yaw; model-test Env-I seed 1 over the window)" if g else "about 2 I "
                "F_wind")
             + ": the standard turbulence of a 21 m/s wind is a quarter of what the basin's "
             "motion needs.")
    hs = getattr(a, "hs_needed", None)
    if hs:
        L.append(f"- With our QTF a sea of Hs {hs['surge']:.1f} m reproduces the paper "
                 "simulation's surge STD (section \"Which Hs\"; the wind sea of 21 m/s at Tp "
                 f"8.64 s has Hs about {a.hs_wind_sea:.1f} m). The basin, however, ran the "
                 "stated Hs 0.5 m, so waves are not what our model-test column misses.")
    L.append("- What remains is in none of our models: thrust losses (ventilation, "
             "thruster-hull and thruster-thruster interaction, the current's inflow; the "
             "plant's thrust is k n|n| with lag and slew), the basin's position reference and "
             "its delays, and the model's asymmetries (the model test's mean yaw of -2.08 deg "
             "in the collinear Env-I). A thrust-loss factor per thruster and angle in "
             "`[plant.*]` is what the plant would need for the first.")
    ps, ms = by.get("psim_env1_all"), V_mt(by, 1, "all", a.seeds)
    if ps and ps.summary and ms:
        q = V.across(ms, "dist", "std")[0] / max(V.fig(ps, "dist", "std"), 1e-9)
        L.append(f"- Sensor noise, the 1st-order motion in the measurements, the EKF and the "
                 f"gusts make our model-test run's BLS distance STD {q:.1f}x our paper "
                 "simulation's in Env-I, "
                 "the same direction as the paper's two columns, but not enough to close the "
                 "gap to the basin.")
    L.append("")
    return L + _not_covered()


def _calm_why(a, by, e, c):
    """Which missing effect leaves a calm cell short, in numbers: the low-frequency load our
    run has (gusts + slow drift, seed 1, window) against Kp x the basin's STD."""
    r = by.get(f"mtest_env{e}_{c}_s1")
    if not (r and r.summary):
        return ""
    try:
        w = _window(a, r, ["X_wind_N", "Y_wind_N", "X_wave2_N", "Y_wave2_N"])
    except (OSError, KeyError, ValueError):
        return ""
    kp = load_toml(V.ves("tanker_mtest"))["control"]["kp"]
    cx = cy = float("nan")
    ps = by.get(f"psim_env{e}_{c}")
    if ps and ps.summary:
        try:
            t0 = V.truth_of(a, ps)
            cx, cy = abs(t0["X_current_N"][0]) / 1e3, abs(t0["Y_current_N"][0]) / 1e3
        except (OSError, KeyError, ValueError):
            pass
    fx = np.std(w["X_wind_N"] + w["X_wave2_N"]) / 1e3
    fy = np.std(w["Y_wind_N"] + w["Y_wave2_N"]) / 1e3
    nx = kp[0] * V.PAPER_STD[e]["surge"][0] / 1e3
    ny = kp[1] * V.PAPER_STD[e]["sway"][0] / 1e3
    return (f"; responsible: the low-frequency load. Ours has {fx:.0f} kN (surge) and "
            f"{fy:.0f} kN (sway) of wind-gust + slow-drift STD; the basin's surge and sway "
            f"STDs of {V.PAPER_STD[e]['surge'][0]} / {V.PAPER_STD[e]['sway'][0]} m need about "
            f"Kp x STD = {nx:.0f} / {ny:.0f} kN. The rest is the basin's own field and "
            "thrusters (non-uniform, unsteady fan wind and current, thrust losses and "
            "transients), none in the plant: it would take an unsteady current (its mean "
            f"load here is {cx:.0f} / {cy:.0f} kN in surge / sway, so a 20 % speed "
            f"fluctuation adds about {0.4 * cx:.0f} / {0.4 * cy:.0f} kN) and thrust-loss "
            "factors per thruster and angle in `[plant.*]`, with basin data to set them")


def _not_covered():
    L = []
    L.append("## What this validation does not cover\n")
    L.append("- The paper's thruster ratings (its figure is lost): ours are typical of the "
             "class (config/vessels/shuttle_tanker.toml) and decide the No.6 cells.\n"
             "- The paper's QTF: ours is constructed (docs/plant-model.md), checked only "
             "against a textbook estimate of its mean (section \"The constructed QTF\").\n"
             "- Wind: a one-point standard gust spectrum (NPD) with a transverse gust, not the "
             "basin's fans (their own spectrum, non-uniform over the model); current "
             "variation and short-crested waves are not in the plant.\n"
             "- The paper's rudder procedure for No.6 is the allocator's rudder model "
             "(docs/minpower.md), not a reproduction of the paper's.\n")
    return L
