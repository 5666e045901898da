#!/usr/bin/env python3
"""Reference vectors for tests/core/test_minpower.c -> tests/ref/minpower_ref.h.

Independent of firmware/core/hf_minpower.c (no code shared, different methods):
  * The tanker's thrusters are read from config/vessels/shuttle_tanker.toml with tomllib.
  * T is built here from the column convention of hf_geometry.h (tunnel: one axial column,
    azimuth / main_rudder: (fx, fy) columns).
  * Unconstrained minimum power: the FULL (m+3) x (m+3) KKT system of [DP-tanker] eq. 22,
        [2W  -T^T] [f     ]   [0  ]
        [T    0  ] [lambda] = [tau],   W = diag(1 / max_fwd_j^2),
    solved with numpy.linalg.solve (equilibrated: f in MN, moments in 100 MN m), for the
    tanker, the tanker with power group 1 (No.1 + No.3) failed, and the two-azimuth example
    of the paper's Fig. 2 (eq. 17).
  * Rudder-limited optimum: scipy.optimize.minimize(method="SLSQP") on f^T W f with T f = tau,
    the rudder cone |fy| <= tan(35 deg) fx of No.6 as two linear inequalities, and every
    thrust limit (tunnel bounds, azimuth / main magnitude discs). The problem is convex, so
    SLSQP's KKT point is the global optimum.
  * Saturated optimum: the same SLSQP problem on demands whose closed form exceeds a thrust
    limit, from two starting points that must agree.
  * Feasibility: the largest s with s*tau producible (SLSQP maximising s), with No.6 either in
    its forward cone or astern along -x (the union is not convex: two convex runs, max).

Run:  /var/cache/holdfast/venv/bin/python tests/ref/gen_minpower.py   (writes minpower_ref.h)
"""
import os
import tomllib

import numpy as np
import scipy
import scipy.optimize

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
RNG = np.random.default_rng(20261213)

TYPES = {"tunnel": 0, "fixed": 1, "azimuth": 2, "main_rudder": 3, "vertical": 4}
N_KKT = 64      # random demands per KKT set
N_RUD = 24      # rudder-limited demands
N_FEAS = 240    # feasibility-classified demands
N_SAT = 24      # saturated (feasible) demands


def load_tanker():
    with open(os.path.join(ROOT, "config", "vessels", "shuttle_tanker.toml"), "rb") as fh:
        doc = tomllib.load(fh)
    thr = []
    for t in doc["thruster"]:
        thr.append(dict(
            id=int(t["id"]), type=TYPES[t["type"]], x=float(t["position_m"][0]),
            y=float(t["position_m"][1]), dir=np.deg2rad(float(t["direction_deg"])),
            fwd=float(t["max_thrust_fwd_N"]), rev=float(t["max_thrust_rev_N"]),
            k=float(t["thrust_coeff_N_s2"]),
            amin=np.deg2rad(float(t.get("angle_min_deg", 0.0))),
            amax=np.deg2rad(float(t.get("angle_max_deg", 0.0))),
            group=int(t["power_group"])))
    return thr


def fig2():
    # Seed Fig. 2 / eq. 17: two azimuths on the centre line, l_x1 ahead of and l_x2 behind the
    # origin. The paper gives no numbers; these are chosen (documented in docs/minpower.md).
    return [dict(id=1, type=2, x=60.0, y=0.0, dir=0.0, fwd=200e3, rev=0.0, k=3.0e4,
                 amin=-np.pi, amax=np.pi, group=1),
            dict(id=2, type=2, x=-40.0, y=0.0, dir=0.0, fwd=300e3, rev=150e3, k=3.0e4,
                 amin=-np.pi, amax=np.pi, group=2)]


def build_T(thr):
    cols, owner, kind = [], [], []
    for i, t in enumerate(thr):
        if t["type"] in (0, 1):
            a = t["dir"]
            cols.append([np.cos(a), np.sin(a), t["x"] * np.sin(a) - t["y"] * np.cos(a)])
            owner.append(i)
            kind.append("axial")
        elif t["type"] in (2, 3):
            cols.append([1.0, 0.0, -t["y"]])
            cols.append([0.0, 1.0, t["x"]])
            owner += [i, i]
            kind += ["fx", "fy"]
    return np.array(cols).T, np.array(owner), kind


def kkt_solve(T, wdiag, tau):
    """Full KKT system of eq. 22, equilibrated (f in MN, moment row in 100 MN m)."""
    m = T.shape[1]
    fs, ms = 1e6, 1e8
    S = np.diag([1.0 / fs, 1.0 / fs, 1.0 / ms])
    Tn = S @ T * fs                      # maps f/fs to tau scaled
    Wn = np.diag(wdiag * fs * fs)
    A = np.zeros((m + 3, m + 3))
    A[:m, :m] = 2.0 * Wn
    A[:m, m:] = -Tn.T
    A[m:, :m] = Tn
    b = np.concatenate([np.zeros(m), S @ tau])
    x = np.linalg.solve(A, b)
    f = x[:m] * fs
    assert np.allclose(T @ f, tau, rtol=1e-10, atol=1e-6), "KKT residual"
    return f


def weights(thr, owner):
    return np.array([1.0 / thr[i]["fwd"] ** 2 for i in owner])


def within_limits(thr, T, owner, kind, f, tol=1e-9):
    for i, t in enumerate(thr):
        js = np.where(owner == i)[0]
        if len(js) == 0:
            continue
        if t["type"] in (0, 1):
            v = f[js[0]]
            if v > t["fwd"] * (1 + tol) or v < -t["rev"] * (1 + tol) - 1e-9:
                return False
        else:
            fx, fy = f[js[0]], f[js[1]]
            if np.hypot(fx, fy) > t["fwd"] * (1 + tol):
                return False
            if t["type"] == 3:
                u = fx * np.cos(t["dir"]) + fy * np.sin(t["dir"])
                w = -fx * np.sin(t["dir"]) + fy * np.cos(t["dir"])
                if u < 0 or not (t["amin"] - 1e-12 <= np.arctan2(w, u) <= t["amax"] + 1e-12):
                    return False
    return True


def slsqp_problem(thr, T, owner, main_mode="cone"):
    """Constraints in utilisation variables g_j = f_j / max_fwd(j)."""
    m = T.shape[1]
    scale = np.array([thr[i]["fwd"] for i in owner])
    cons, bounds = [], []
    for j in range(m):
        t = thr[owner[j]]
        if t["type"] in (0, 1):
            bounds.append((-t["rev"] / t["fwd"], 1.0))
        else:
            bounds.append((-1.0, 1.0))
    for i, t in enumerate(thr):
        js = np.where(owner == i)[0]
        if t["type"] in (2, 3):
            jx, jy = js

            def disc(g, jx=jx, jy=jy):
                return 1.0 - g[jx] ** 2 - g[jy] ** 2

            def disc_j(g, jx=jx, jy=jy):
                d = np.zeros_like(g)
                d[jx], d[jy] = -2 * g[jx], -2 * g[jy]
                return d
            cons.append(dict(type="ineq", fun=disc, jac=disc_j))
        if t["type"] == 3:
            assert abs(t["dir"]) < 1e-12 and abs(t["amin"] + t["amax"]) < 1e-12
            if main_mode == "cone":
                ta = np.tan(t["amax"])
                for sgn in (1.0, -1.0):
                    a = np.zeros(m)
                    a[jx], a[jy] = ta, -sgn
                    cons.append(dict(type="ineq", fun=lambda g, a=a: a @ g[: len(a)],
                                     jac=lambda g, a=a: np.concatenate([a, np.zeros(len(g) - len(a))])))
            else:  # astern along -x only
                bounds[jx] = (-t["rev"] / t["fwd"], 1.0)
                bounds[jy] = (0.0, 0.0)
    return scale, cons, bounds


def slsqp_opt(thr, T, owner, tau, g0):
    scale, cons, bounds = slsqp_problem(thr, T, owner, "cone")
    rs = np.array([1e6, 1e6, 1e8])
    A = (T * scale) / rs[:, None]
    b = tau / rs
    cons = cons + [dict(type="eq", fun=lambda g: A @ g - b, jac=lambda g: A)]
    res = scipy.optimize.minimize(lambda g: g @ g, g0, jac=lambda g: 2 * g, method="SLSQP",
                                  bounds=bounds, constraints=cons,
                                  options=dict(ftol=1e-15, maxiter=1000))
    assert res.success, res.message
    return res.x * scale, float(res.x @ res.x)


def smax(thr, T, owner, tau):
    """Largest s <= 4 with s*tau producible (max over the two convex main modes)."""
    best = 0.0
    m = T.shape[1]
    rs = np.array([1e6, 1e6, 1e8])
    for mode in ("cone", "astern"):
        scale, cons, bounds = slsqp_problem(thr, T, owner, mode)
        A = (T * scale) / rs[:, None]
        b = tau / rs
        c2 = [dict(type="ineq", fun=(lambda z, c=c: c["fun"](z[:m])),
                   jac=(lambda z, c=c: np.concatenate([c["jac"](z[:m]), [0.0]])))
              for c in cons]
        c2.append(dict(type="eq", fun=lambda z: A @ z[:m] - z[m] * b,
                       jac=lambda z: np.hstack([A, -b[:, None]])))
        z0 = np.zeros(m + 1)
        res = scipy.optimize.minimize(lambda z: -z[m], z0,
                                      jac=lambda z: np.concatenate([np.zeros(m), [-1.0]]),
                                      method="SLSQP", bounds=bounds + [(0.0, 4.0)],
                                      constraints=c2, options=dict(ftol=1e-12, maxiter=1000))
        if res.success or res.status == 9:
            # Verify the point really is feasible before trusting s.
            z = res.x
            ok = all(c["fun"](z) >= -1e-7 for c in c2 if c["type"] == "ineq")
            ok = ok and np.allclose(A @ z[:m], z[m] * b, atol=1e-7)
            if ok:
                best = max(best, float(z[m]))
    return best


def py_rudder(thr, T, owner, tau, variant):
    """Independent numpy version of the two rudder procedures (no other active limit)."""
    w = weights(thr, owner)
    f = kkt_solve(T, w, tau)
    i6 = [i for i, t in enumerate(thr) if t["type"] == 3][0]
    jx, jy = np.where(owner == i6)[0]
    t6 = thr[i6]
    ang = np.arctan2(f[jy], f[jx])
    lim = t6["amax"] if ang > 0 else t6["amin"]
    keep = [j for j in range(T.shape[1]) if j not in (jx, jy)]
    if variant == "seed":
        mag = min(np.hypot(f[jx], f[jy]), t6["fwd"])
        fixed = mag * np.array([np.cos(lim), np.sin(lim)])
        rest = tau - T[:, [jx, jy]] @ fixed
        fr = kkt_solve(T[:, keep], w[keep], rest)
        out = np.zeros(T.shape[1])
        out[keep] = fr
        out[[jx, jy]] = fixed
    else:
        col = np.array([np.cos(lim), np.sin(lim), t6["x"] * np.sin(lim) - t6["y"] * np.cos(lim)])
        T2 = np.column_stack([T[:, keep], col])
        w2 = np.concatenate([w[keep], [1.0 / t6["fwd"] ** 2]])
        fr = kkt_solve(T2, w2, tau)
        out = np.zeros(T.shape[1])
        out[keep] = fr[:-1]
        out[[jx, jy]] = fr[-1] * np.array([np.cos(lim), np.sin(lim)])
    return out, float(np.sum(w * out ** 2))


def c_arr(name, a, fmt="%.17g"):
    a = np.atleast_2d(a)
    rows = ",\n".join("    {" + ", ".join(fmt % v for v in r) + "}" for r in a)
    return "static const double %s[%d][%d] = {\n%s};\n" % (name, a.shape[0], a.shape[1], rows)


def c_vec(name, v, ctype="double", fmt="%.17g"):
    return "static const %s %s[%d] = {%s};\n" % (ctype, name, len(v), ", ".join(fmt % x for x in v))


def thr_table(name, thr):
    lines = []
    for t in thr:
        lines.append("    {%d, %d, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %d}" % (
            t["id"], t["type"], t["x"], t["y"], t["dir"], t["fwd"], t["rev"], t["k"], t["amin"],
            t["amax"], t["group"]))
    return "static const mpref_thr_t %s[%d] = {\n%s};\n" % (name, len(thr), ",\n".join(lines))


def main():
    tanker = load_tanker()
    T, owner, kind = build_T(tanker)
    w = weights(tanker, owner)
    m = T.shape[1]
    span = np.array([1.2e6, 0.9e6, 1.2e8])

    # --- KKT references ---------------------------------------------------------------
    tk_tau = RNG.uniform(-1, 1, (N_KKT, 3)) * span
    tk_tau[0] = [0.0, 0.0, 0.0]
    tk_f = np.array([kkt_solve(T, w, t) for t in tk_tau])
    tk_in = np.array([1 if within_limits(tanker, T, owner, kind, f) else 0 for f in tk_f])
    # Also a set of small demands, most inside every limit (the step() must equal KKT there).
    sm_tau = RNG.uniform(-1, 1, (N_KKT, 3)) * span * 0.25
    sm_f = np.array([kkt_solve(T, w, t) for t in sm_tau])
    sm_in = np.array([1 if within_limits(tanker, T, owner, kind, f) else 0 for f in sm_f])

    g1 = [j for j in range(m) if tanker[owner[j]]["group"] != 1]
    g1_tau = RNG.uniform(-1, 1, (N_KKT, 3)) * span * 0.5
    g1_f = np.zeros((N_KKT, m))
    for k, t in enumerate(g1_tau):
        g1_f[k, g1] = kkt_solve(T[:, g1], w[g1], t)

    f2 = fig2()
    T2, own2, kind2 = build_T(f2)
    w2 = weights(f2, own2)
    f2_tau = RNG.uniform(-1, 1, (N_KKT, 3)) * np.array([4e5, 4e5, 2e7])
    f2_f = np.array([kkt_solve(T2, w2, t) for t in f2_tau])

    # --- rudder-limited demands ----------------------------------------------------------
    i6 = [i for i, t in enumerate(tanker) if t["type"] == 3][0]
    jx, jy = np.where(owner == i6)[0]
    rud_tau, rud_opt_f, rud_opt_c, rud_seed_c, rud_free_c = [], [], [], [], []
    tries = 0
    while len(rud_tau) < N_RUD:
        tries += 1
        assert tries < 200000
        tau = RNG.uniform(-1, 1, 3) * np.array([0.8e6, 0.5e6, 0.6e8])
        f = kkt_solve(T, w, tau)
        ang = np.arctan2(f[jy], f[jx])
        if not (f[jx] > 0 and abs(ang) > tanker[i6]["amax"] + np.deg2rad(3)):
            continue
        fs, cs = py_rudder(tanker, T, owner, tau, "seed")
        ff, cf = py_rudder(tanker, T, owner, tau, "free")
        if not (within_limits(tanker, T, owner, kind, ff, 0.0) and
                within_limits(tanker, T, owner, kind, fs, 0.0)):
            continue
        g0 = ff / np.array([tanker[i]["fwd"] for i in owner])
        fo, co = slsqp_opt(tanker, T, owner, tau, g0)
        # keep the cases where only the rudder limit is active at the optimum
        util = [np.hypot(fo[jx], fo[jy]) / tanker[i6]["fwd"]]
        if max(np.abs(fo / np.array([tanker[i]["fwd"] for i in owner]))) > 0.97 or util[0] > 0.97:
            continue
        rud_tau.append(tau)
        rud_opt_f.append(fo)
        rud_opt_c.append(co)
        rud_seed_c.append(cs)
        rud_free_c.append(cf)
    rud_tau = np.array(rud_tau)

    # --- feasibility classes -------------------------------------------------------------
    feas_tau = RNG.uniform(-1, 1, (N_FEAS, 3)) * np.array([2.6e6, 1.8e6, 2.4e8])
    feas_s = np.array([smax(tanker, T, owner, t) for t in feas_tau])
    feas_s_n = np.array([smax(tanker, T, owner, np.array([0.0, 0.0, t[2]])) for t in feas_tau])
    feas_s_yn = np.array([smax(tanker, T, owner, np.array([0.0, t[1], t[2]])) for t in feas_tau])

    # --- saturated demands (own generator: the streams above stay as they were) ------------
    # Demands like the bench's saturated class (surge ahead, closed form beyond a thrust limit,
    # feasible), optimum by SLSQP with the discs, the rudder cone and every bound (convex:
    # the main propeller ahead), from two starting points; the lower cost is kept and the two
    # must agree to 1e-9 relative (else the demand is skipped).
    rng_sat = np.random.default_rng(20261214)
    sat_tau, sat_c = [], []
    sat_tries = 0
    while len(sat_tau) < N_SAT:
        sat_tries += 1
        assert sat_tries < 20000
        tau = np.array([rng_sat.uniform(2e5, 2.0e6), rng_sat.uniform(-9e5, 9e5),
                        rng_sat.uniform(-9e7, 9e7)])
        f = kkt_solve(T, w, tau)
        util = max(np.hypot(f[jx], f[jy]) / tanker[i6]["fwd"],
                   max(abs(f[j]) / tanker[owner[j]]["fwd"] for j in range(m)))
        if util < 1.05 or f[jx] <= 0:
            continue
        fmaxv = np.array([tanker[i]["fwd"] for i in owner])
        try:
            _, c1 = slsqp_opt(tanker, T, owner, tau, np.clip(f / fmaxv, -1, 1) / util)
            _, c2 = slsqp_opt(tanker, T, owner, tau, np.zeros(m))
        except AssertionError:
            continue
        if abs(c1 - c2) > 1e-9 * min(c1, c2):
            continue
        sat_tau.append(tau)
        sat_c.append(min(c1, c2))
    sat_tau = np.array(sat_tau)

    # --- header --------------------------------------------------------------------------
    out = []
    out.append("/* Generated by tests/ref/gen_minpower.py -- do not edit. numpy %s, scipy %s */\n"
               % (np.__version__, scipy.__version__))
    out.append("#ifndef MINPOWER_REF_H\n#define MINPOWER_REF_H\n#include <stdint.h>\n\n")
    out.append("/* One thruster: id, type (0 tunnel, 2 azimuth, 3 main_rudder), x m, y m, dir rad,\n"
               " * max_fwd N, max_rev N, k N s^2, angle_min rad, angle_max rad, power group. */\n")
    out.append("typedef struct {\n    int32_t id, type;\n    double x, y, dir, fwd, rev, k, amin, amax;\n"
               "    int32_t group;\n} mpref_thr_t;\n\n")
    out.append("#define MPREF_TANKER_N %d\n#define MPREF_TANKER_M %d\n" % (len(tanker), m))
    out.append(thr_table("mpref_tanker", tanker))
    out.append("#define MPREF_FIG2_N %d\n#define MPREF_FIG2_M %d\n" % (len(f2), T2.shape[1]))
    out.append(thr_table("mpref_fig2", f2))
    out.append("\n/* T of the tanker as built here (SI), for a geometry cross-check. */\n")
    out.append(c_arr("mpref_tanker_T", T))
    out.append("\n/* Full KKT (eq. 22) solutions, all thrusters, no limit considered. */\n")
    out.append("#define MPREF_NKKT %d\n" % N_KKT)
    out.append(c_arr("mpref_tk_tau", tk_tau))
    out.append(c_arr("mpref_tk_f", tk_f))
    out.append(c_vec("mpref_tk_inside", tk_in, "uint8_t", "%d"))
    out.append("/* Small demands: KKT solution; inside = it respects every limit and the rudder. */\n")
    out.append(c_arr("mpref_sm_tau", sm_tau))
    out.append(c_arr("mpref_sm_f", sm_f))
    out.append(c_vec("mpref_sm_inside", sm_in, "uint8_t", "%d"))
    out.append("/* Power group 1 (No.1 + No.3) failed: KKT over the remaining columns. */\n")
    out.append(c_arr("mpref_g1_tau", g1_tau))
    out.append(c_arr("mpref_g1_f", g1_f))
    out.append("/* Seed Fig. 2: two azimuths, KKT solutions. */\n")
    out.append(c_arr("mpref_f2_tau", f2_tau))
    out.append(c_arr("mpref_f2_f", f2_f))
    out.append("\n/* Rudder-limited demands (No.6's virtual azimuth beyond +-35 deg): SLSQP optimum\n"
               " * with the rudder cone and all limits, and numpy costs of the paper procedure and\n"
               " * of the free-magnitude variant. cost = f^T W f, W = diag(1/max_fwd^2). */\n")
    out.append("#define MPREF_NRUD %d\n" % N_RUD)
    out.append(c_arr("mpref_rud_tau", rud_tau))
    out.append(c_arr("mpref_rud_opt_f", np.array(rud_opt_f)))
    out.append(c_vec("mpref_rud_opt_cost", rud_opt_c))
    out.append(c_vec("mpref_rud_seed_cost", rud_seed_c))
    out.append(c_vec("mpref_rud_free_cost", rud_free_c))
    out.append("\n/* Saturated demands (closed form beyond a thrust limit, feasible, No.6 ahead): SLSQP\n"
               " * optimum cost with discs, rudder cone and bounds (two starts agreeing to 1e-9). */\n")
    out.append("#define MPREF_NSAT %d\n" % N_SAT)
    out.append(c_arr("mpref_sat_tau", sat_tau))
    out.append(c_vec("mpref_sat_opt_cost", sat_c))
    out.append("\n/* Feasibility: smax = largest s <= 4 with s*tau producible within all limits;\n"
               " * smax_n for (0, 0, N), smax_yn for (0, Y, N). */\n")
    out.append("#define MPREF_NFEAS %d\n" % N_FEAS)
    out.append(c_arr("mpref_feas_tau", feas_tau))
    out.append(c_vec("mpref_feas_smax", feas_s))
    out.append(c_vec("mpref_feas_smax_n", feas_s_n))
    out.append(c_vec("mpref_feas_smax_yn", feas_s_yn))
    out.append("\n#endif\n")
    with open(os.path.join(HERE, "minpower_ref.h"), "w") as fh:
        fh.write("".join(out))
    print("tanker inside-limit KKT cases: %d/%d (small: %d/%d)" % (tk_in.sum(), N_KKT, sm_in.sum(), N_KKT))
    print("rudder cases: %d (tries %d); cost paper/opt mean %.4f, free/opt mean %.6f, max %.6f" % (
        N_RUD, tries, np.mean(np.array(rud_seed_c) / rud_opt_c), np.mean(np.array(rud_free_c) / rud_opt_c),
        np.max(np.array(rud_free_c) / rud_opt_c)))
    print("feasibility: smax>=1.02: %d, <=0.98: %d, between: %d" % (
        (feas_s >= 1.02).sum(), (feas_s <= 0.98).sum(), ((feas_s > 0.98) & (feas_s < 1.02)).sum()))
    print("saturated cases: %d (tries %d), cost %.4f .. %.4f" % (N_SAT, sat_tries, min(sat_c), max(sat_c)))


if __name__ == "__main__":
    main()
