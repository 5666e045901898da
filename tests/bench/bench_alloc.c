/// @file bench_alloc.c
/// Allocation benchmarks: the Walsh allocator on the ROV X layout and the minimum-power
/// allocator on the shuttle tanker, on the problems of alloc_problems.h, compared against the
/// baselines of bench_baselines.c (same data, same run of tools/bench).
///
///  walsh4.<f64|f32|q31>.<healthy|failed>        hf_walsh_alloc / hf_walsh_alloc_q31 (the hot
///      path the allocator documents for this comparison): target <= 2x the instructions of
///      dense43.<type>.<same> (f = P tau, precomputed 4x3 pseudo-inverse).
///  walsh4.<f64|f32>.nominal                     hf_walsh_alloc_nominal (eq. 13 without the
///      failure-mode dispatch), informative.
///  walsh4.<type>.step.<healthy|failed>          the full step (checks, limits, achieved tau):
///      informative ratio against the same dense product.
///  minpower.<f64|f32>.<free|rudder|saturated>   hf_minpower_step with all thrusters ready.
///      Targets (as interpreted in docs/minpower.md): the GSL SVD weighted
///      pseudo-inverse solves the same problem only when no constraint is active, so
///      ">= 20x faster than GSL" applies to .free (instructions and ns); ">= 100x faster than
///      SLSQP at equal cost" applies to the constrained classes .rudder and .saturated, the
///      check verifying equal cost (1e-6 relative in double, 1e-4 in float) on every demand.
///      The GSL rows of the constrained classes are information only (GSL does not solve them).
///  minpower.<type>.free.eq                      hf_minpower_solve_eq, the bare closed form
///      (informative ratio against the GSL baseline).
///  alloc.<type>.<tanker_free|rov>.<direct|facade>  one allocation and thruster mapping, as the
///      controller tick makes it: .direct calls the method and hf_thrmap_step itself (what the
///      controller did before hf_alloc.h), .facade calls hf_alloc_step. The check: both give the
///      same f and commands bit for bit; the ratio facade/direct is the facade's own cost.
#include <math.h>
#include <stdio.h>

#include <string.h>

#include "alloc_problems.h"
#include "hf_alloc.h"
#include "hf_bench.h"
#include "hf_fixed.h"
#include "hf_minpower.h"
#include "hf_test_vessels.h"
#include "hf_walsh.h"

#if HF_REAL_IS_FLOAT
#define REAL_TOL 1e-5
#define COST_TOL 1e-4
#else
#define REAL_TOL 1e-12
#define COST_TOL 1e-6
#endif

static hf_bp_rov_t rov;
static int rov_ready;

// ---- Walsh -------------------------------------------------------------------------------------

typedef struct {
    uint32_t failed; ///< failed thruster index, 4 = none
    hf_walsh_t w;
    double p[4][3]; ///< reference pseudo-inverse (GSL), double
    q31_t tau_q[HF_BP_ROV_NTAU][3];
    hf_real_t f[HF_WALSH_MAX_N];
    q31_t f_q[HF_WALSH_MAX_N];
    hf_walsh_output_t out;
    hf_walsh_q31_output_t out_q;
} walsh_ctx_t;

static walsh_ctx_t wk_healthy = {.failed = 4u};
static walsh_ctx_t wk_failed = {.failed = HF_BP_ROV_FAILED};

static int walsh_setup(void *vctx)
{
    walsh_ctx_t *c = vctx;
    if (!rov_ready) {
        hf_bp_rov_init(&rov);
        rov_ready = 1;
    }
    hf_walsh_config_t cfg;
    hf_walsh_config_default(&cfg, 4, 3);
    for (int r = 0; r < 3; ++r) {
        for (int i = 0; i < 4; ++i) {
            cfg.t[r][i] = (hf_real_t)rov.t[r][i];
        }
    }
    for (int i = 0; i < 4; ++i) {
        cfg.max_fwd_N[i] = (hf_real_t)rov.max_N;
        cfg.max_rev_N[i] = (hf_real_t)rov.max_N;
    }
    if (hf_walsh_init(&c->w, &cfg) != HF_OK) {
        return -1;
    }
    if (c->failed < 4 && hf_walsh_set_failed(&c->w, (hf_col_mask_t)1u << c->failed) != HF_OK) {
        return -1;
    }
    if (hf_bp_rov_pinv(&rov, c->failed, c->p) != 0) {
        return -1;
    }
    for (int k = 0; k < HF_BP_ROV_NTAU; ++k) {
        for (int j = 0; j < 3; ++j) {
            c->tau_q[k][j] = hf_q31_from_f64(rov.tau[k][j] / (double)c->w.fixed.cap[j]);
        }
    }
    return 0;
}

static void walsh_run(void *vctx, uint32_t i)
{
    walsh_ctx_t *c = vctx;
    hf_walsh_alloc(&c->w, rov.tau_r[i % HF_BP_ROV_NTAU], c->f);
    hf_bench_consume((double)c->f[0]);
}

static void walsh_nominal_run(void *vctx, uint32_t i)
{
    walsh_ctx_t *c = vctx;
    hf_walsh_alloc_nominal(&c->w, rov.tau_r[i % HF_BP_ROV_NTAU], c->f);
    hf_bench_consume((double)c->f[0]);
}

static void walsh_step_run(void *vctx, uint32_t i)
{
    walsh_ctx_t *c = vctx;
    hf_walsh_step(&c->w, rov.tau_r[i % HF_BP_ROV_NTAU], &c->out);
    hf_bench_consume((double)c->out.f_N[0]);
}

/// Hot path against the GSL pseudo-inverse: max |f - P tau| / 750 N; failed thrust exactly 0.
static int walsh_check(void *vctx, char *note, size_t cap)
{
    walsh_ctx_t *c = vctx;
    double worst = 0.0, fail_abs = 0.0;
    for (int k = 0; k < HF_BP_ROV_NTAU; ++k) {
        hf_walsh_alloc(&c->w, rov.tau_r[k], c->f);
        for (int i = 0; i < 4; ++i) {
            const double ref = c->p[i][0] * rov.tau[k][0] + c->p[i][1] * rov.tau[k][1] +
                               c->p[i][2] * rov.tau[k][2];
            worst = fmax(worst, fabs((double)c->f[i] - ref) / rov.max_N);
        }
        if (c->failed < 4) {
            fail_abs = fmax(fail_abs, fabs((double)c->f[c->failed]));
        }
    }
    snprintf(note, cap, "max|f - pinv tau|/750 N = %.1e, |f_failed| = %g", worst, fail_abs);
    return worst <= REAL_TOL && fail_abs == 0.0 ? 0 : 1;
}

/// Full step: status OK, every thrust finite and within +-750 N, equal to the clamped reference.
static int walsh_step_check(void *vctx, char *note, size_t cap)
{
    walsh_ctx_t *c = vctx;
    double worst = 0.0, fmaxabs = 0.0;
    int bad = 0;
    for (int k = 0; k < HF_BP_ROV_NTAU; ++k) {
        hf_walsh_step(&c->w, rov.tau_r[k], &c->out);
        bad += c->out.status != HF_OK;
        for (int i = 0; i < 4; ++i) {
            const double ref = c->p[i][0] * rov.tau[k][0] + c->p[i][1] * rov.tau[k][1] +
                               c->p[i][2] * rov.tau[k][2];
            const double fi = (double)c->out.f_N[i];
            bad += !isfinite(fi);
            worst = fmax(worst, fabs(fi - fmin(fmax(ref, -rov.max_N), rov.max_N)) / rov.max_N);
            fmaxabs = fmax(fmaxabs, fabs(fi));
        }
    }
    snprintf(note, cap, "max|f - clamp(pinv tau)|/750 N = %.1e, max|f| = %.1f N, bad = %d", worst,
             fmaxabs, bad);
    return worst <= REAL_TOL && fmaxabs <= rov.max_N && bad == 0 ? 0 : 1;
}

#if !HF_REAL_IS_FLOAT
static void walsh_q31_run(void *vctx, uint32_t i)
{
    walsh_ctx_t *c = vctx;
    hf_walsh_alloc_q31(&c->w, c->tau_q[i % HF_BP_ROV_NTAU], c->f_q);
    hf_bench_consume((double)c->f_q[0]);
}

static void walsh_q31_step_run(void *vctx, uint32_t i)
{
    walsh_ctx_t *c = vctx;
    hf_walsh_step_q31(&c->w, c->tau_q[i % HF_BP_ROV_NTAU], &c->out_q);
    hf_bench_consume((double)c->out_q.f[0]);
}

/// Q31 against the double reference P tau_q in LSB, within the bound hf_walsh.h documents
/// (d 2^(g-1) nominal, d 2^g one failure, + 1 for the reference's rounding); the Q31 scaling is
/// the dense43.q31 baseline's (cap_j = sum_i |T_ji| f_full).
static int walsh_q31_check(void *vctx, char *note, size_t cap)
{
    walsh_ctx_t *c = vctx;
    const double f_full = (double)c->w.fixed.f_full_N;
    double worst = 0.0, cap_err = fabs(f_full - rov.max_N) / rov.max_N;
    for (int j = 0; j < 3; ++j) {
        double cj = 0.0;
        for (int i = 0; i < 4; ++i) {
            cj += fabs(rov.t[j][i]) * rov.max_N;
        }
        cap_err = fmax(cap_err, fabs((double)c->w.fixed.cap[j] - cj) / cj);
    }
    const int supported = hf_walsh_q31_supported(&c->w);
    for (int k = 0; k < HF_BP_ROV_NTAU; ++k) {
        hf_walsh_alloc_q31(&c->w, c->tau_q[k], c->f_q);
        for (int i = 0; i < 4; ++i) {
            double ref = 0.0;
            for (int j = 0; j < 3; ++j) {
                ref += c->p[i][j] * hf_q31_to_f64(c->tau_q[k][j]) * (double)c->w.fixed.cap[j];
            }
            const double ref_q =
                fmax(fmin(ref / f_full * 2147483648.0, 2147483647.0), -2147483648.0);
            worst = fmax(worst, fabs((double)c->f_q[i] - ref_q));
        }
    }
    const double bound = 3.0 * ldexp(1.0, (int)c->w.fixed.guard - (c->failed < 4 ? 0 : 1)) + 1.0;
    snprintf(note, cap, "max|f_q - f_ref| = %.0f LSB (bound %.0f, guard %u), scaling rel err %.1e",
             worst, bound, c->w.fixed.guard, cap_err);
    return supported && worst <= bound && cap_err <= 1e-12 ? 0 : 1;
}

/// Fixed full step: integer path used, status OK, thrusts within the Q31 limits.
static int walsh_q31_step_check(void *vctx, char *note, size_t cap)
{
    walsh_ctx_t *c = vctx;
    int bad = 0;
    int64_t fmaxabs = 0;
    for (int k = 0; k < HF_BP_ROV_NTAU; ++k) {
        hf_walsh_step_q31(&c->w, c->tau_q[k], &c->out_q);
        bad += c->out_q.status != HF_OK || c->out_q.used_real;
        for (int i = 0; i < 4; ++i) {
            const int64_t a = c->out_q.f[i] < 0 ? -(int64_t)c->out_q.f[i] : c->out_q.f[i];
            fmaxabs = a > fmaxabs ? a : fmaxabs;
            bad += c->out_q.f[i] > c->w.fixed.lim_fwd[i] ||
                   -(int64_t)c->out_q.f[i] > c->w.fixed.lim_rev[i];
        }
    }
    snprintf(note, cap, "max|f_q| = %.6f of full scale, bad = %d", (double)fmaxabs / 2147483648.0,
             bad);
    return bad == 0 ? 0 : 1;
}
#endif

// ---- minimum power -----------------------------------------------------------------------------

static hf_bp_tanker_t tanker;
static hf_minpower_t mp;
static int mp_ready;

typedef struct {
    hf_bp_class_t cls;
    hf_minpower_output_t out;
    double f_ref[HF_BL_MAX_COLS];
} mp_ctx_t;

static mp_ctx_t mk_free = {.cls = HF_BP_FREE};
static mp_ctx_t mk_rudder = {.cls = HF_BP_RUDDER};
static mp_ctx_t mk_sat = {.cls = HF_BP_SATURATED};

/// All six thrusters ready.
#define MP_READY ((hf_thr_mask_t)0x3Fu)

static int mp_setup(void *vctx)
{
    (void)vctx;
    if (hf_bp_tanker_init(&tanker) != 0) {
        return -1;
    }
    if (!mp_ready) {
        if (hf_minpower_init(&mp, &tanker.vessel, NULL) != HF_OK) {
            return -1;
        }
        mp_ready = 1;
    }
    return 0;
}

static void mp_run(void *vctx, uint32_t i)
{
    mp_ctx_t *c = vctx;
    hf_minpower_step(&mp, tanker.tau_r[c->cls][i % HF_BP_TANKER_NTAU], MP_READY, &c->out);
    hf_bench_consume((double)c->out.f[0]);
}

static void mp_eq_run(void *vctx, uint32_t i)
{
    mp_ctx_t *c = vctx;
    hf_minpower_solve_eq(&mp, tanker.tau_r[c->cls][i % HF_BP_TANKER_NTAU], MP_READY, &c->out);
    hf_bench_consume((double)c->out.f[0]);
}

/// Against the independent references on every demand of the class:
///  free:      f equal to the GSL weighted pseudo-inverse, no flag;
///  rudder:    tau met, RUDDER_LIMIT flagged, cost equal to the SLSQP optimum;
///  saturated: tau met, SATURATED flagged, cost equal to the SLSQP optimum;
/// and always: limits kept (utilisation <= 1, rudder <= 35 deg), cost = sum (f/max)^2.
static int mp_check_impl(mp_ctx_t *c, int eq_only, char *note, size_t cap)
{
    double dcost = 0.0, dsigned = 0.0, dtau = 0.0, df = 0.0, umax = 0.0, rmax = 0.0, dself = 0.0;
    int flag_bad = 0;
    for (int k = 0; k < HF_BP_TANKER_NTAU; ++k) {
        const double *tau = tanker.tau[c->cls][k];
        if (eq_only) {
            hf_minpower_solve_eq(&mp, tanker.tau_r[c->cls][k], MP_READY, &c->out);
        } else {
            hf_minpower_step(&mp, tanker.tau_r[c->cls][k], MP_READY, &c->out);
        }
        double f[HF_BL_MAX_COLS], cost = 0.0;
        for (size_t j = 0; j < tanker.m; ++j) {
            f[j] = (double)c->out.f[j];
            cost += (f[j] / tanker.fmax[j]) * (f[j] / tanker.fmax[j]);
        }
        dself = fmax(dself, fabs(cost - (double)c->out.cost) / fmax(cost, 1e-30));
        dtau = fmax(dtau, hf_bl_slsqp_residual(&tanker.slsqp, tau, f));
        double u, r;
        hf_bp_tanker_usage(&tanker, f, &u, &r);
        umax = fmax(umax, u);
        rmax = fmax(rmax, r);
        const uint32_t fl = c->out.flags;
        if (c->cls == HF_BP_FREE) {
            hf_bl_wpinv_solve(&tanker.gsl, tau, c->f_ref);
            double ref_cost = 0.0;
            for (size_t j = 0; j < tanker.m; ++j) {
                df = fmax(df, fabs(f[j] - c->f_ref[j]) / tanker.fmax[j]);
                ref_cost += (c->f_ref[j] / tanker.fmax[j]) * (c->f_ref[j] / tanker.fmax[j]);
            }
            dcost = fmax(dcost, fabs(cost - ref_cost) / ref_cost);
            flag_bad += fl != 0;
        } else {
            const double ref = tanker.slsqp_cost[c->cls][k];
            if (fabs(cost - ref) / ref > dcost) {
                dcost = fabs(cost - ref) / ref;
                dsigned = (cost - ref) / ref;
            }
            const uint32_t want =
                c->cls == HF_BP_RUDDER ? HF_MP_FLAG_RUDDER_LIMIT : HF_MP_FLAG_SATURATED;
            flag_bad += !(fl & want) || (fl & HF_MP_FLAG_INFEASIBLE);
        }
    }
    const double limit_tol = HF_REAL_IS_FLOAT ? 1e-5 : 1e-9;
    if (c->cls == HF_BP_FREE) {
        snprintf(note, cap,
                 "vs GSL: max|df|/max = %.1e, cost rel diff %.1e; rel|T f - tau| %.1e; "
                 "flags bad %d; out.cost rel err %.1e",
                 df, dcost, dtau, flag_bad, dself);
    } else {
        snprintf(note, cap,
                 "vs SLSQP: cost rel diff max %.2e (signed %+.2e, tol %.0e); rel|T f - tau| %.1e; "
                 "max util "
                 "%.6f, rudder %.4f deg; flags bad %d; out.cost rel err %.1e",
                 dcost, dsigned, COST_TOL, dtau, umax, rmax, flag_bad, dself);
    }
    const int ok = dself <= COST_TOL && dcost <= COST_TOL &&
                   dtau <= (HF_REAL_IS_FLOAT ? 1e-5 : 1e-9) && flag_bad == 0 &&
                   (eq_only || (umax <= 1.0 + limit_tol && rmax <= 35.0 + 1e-4)) &&
                   (c->cls != HF_BP_FREE || df <= (HF_REAL_IS_FLOAT ? 1e-5 : 1e-9));
    return ok ? 0 : 1;
}

static int mp_check(void *vctx, char *note, size_t cap)
{
    return mp_check_impl(vctx, 0, note, cap);
}

static int mp_eq_check(void *vctx, char *note, size_t cap)
{
    return mp_check_impl(vctx, 1, note, cap);
}

// ---- the facade (hf_alloc.h) against calling the method and the mapping directly ------------

typedef struct {
    int rov;               ///< 0: tanker (minimum power, free demands), 1: ROV (Walsh)
    hf_vessel_t vessel;    ///< the vessel
    hf_cfgmat_t cm;        ///< its T (Walsh columns)
    hf_alloc_t a;          ///< the facade
    hf_alloc_output_t out; ///< its output
    /* direct path: the method's own state and the mapping */
    hf_walsh_t w;
    hf_walsh_output_t wo;
    hf_minpower_t m;
    hf_minpower_output_t mo;
    hf_thrmap_t map;
    hf_real_t f[HF_MAX_GEN];
    hf_thrmap_output_t thr;
    hf_thr_mask_t ready;
} fa_ctx_t;

static fa_ctx_t fa_tanker = {.rov = 0};
static fa_ctx_t fa_rov = {.rov = 1};

static const hf_real_t *fa_tau(const fa_ctx_t *c, uint32_t i)
{
    return c->rov ? rov.tau_r[i % HF_BP_ROV_NTAU] : tanker.tau_r[HF_BP_FREE][i % HF_BP_TANKER_NTAU];
}

static int fa_setup(void *vctx)
{
    fa_ctx_t *c = vctx;
    if (!rov_ready) {
        hf_bp_rov_init(&rov);
        rov_ready = 1;
    }
    if (hf_bp_tanker_init(&tanker) != 0) {
        return -1;
    }
    c->vessel = c->rov ? hf_test_rov() : tanker.vessel;
    c->ready = (hf_thr_mask_t)((1u << c->vessel.n_thrusters) - 1u);
    hf_alloc_config_t cfg;
    hf_alloc_config_default(&cfg);
    cfg.method = c->rov ? HF_ALLOC_WALSH : HF_ALLOC_MINPOWER;
    if (hf_alloc_init(&c->a, &c->vessel, &cfg) != HF_OK ||
        hf_cfgmat_build(&c->cm, &c->vessel) != HF_OK ||
        hf_thrmap_init(&c->map, &c->vessel) != HF_OK) {
        return -1;
    }
    if (c->rov) {
        if (hf_walsh_init_cfgmat(&c->w, &c->cm, &c->vessel, NULL) != HF_OK) {
            return -1;
        }
    } else if (hf_minpower_init(&c->m, &c->vessel, NULL) != HF_OK) {
        return -1;
    }
    return 0;
}

/// The direct path, as hf_controller.c allocated before the facade: the method's step, f copied
/// into a HF_MAX_GEN array, hf_thrmap_step, thrusters not ready zeroed.
static void fa_direct(fa_ctx_t *c, uint32_t i)
{
    const hf_real_t *tau = fa_tau(c, i);
    if (c->rov) {
        hf_walsh_step(&c->w, tau, &c->wo);
        for (uint32_t j = 0; j < HF_MAX_GEN; ++j) {
            c->f[j] = j < c->w.n ? c->wo.f_N[j] : HF_R(0.0);
        }
    } else {
        hf_minpower_step(&c->m, tau, c->ready, &c->mo);
        for (uint32_t j = 0; j < HF_MAX_GEN; ++j) {
            c->f[j] = j < c->mo.m ? c->mo.f[j] : HF_R(0.0);
        }
    }
    hf_thrmap_step(&c->map, c->f, NULL, &c->thr);
    for (uint32_t k = 0; k < c->vessel.n_thrusters; ++k) {
        if (((c->ready >> k) & 1u) == 0u) {
            c->thr.cmd[k].thrust_N = HF_R(0.0);
            c->thr.cmd[k].speed_rps = HF_R(0.0);
        }
    }
}

static void fa_facade(fa_ctx_t *c, uint32_t i)
{
    const hf_real_t *tau = fa_tau(c, i);
    const hf_alloc_input_t in = {{tau[0], tau[1], tau[2]}, c->ready, NULL};
    hf_alloc_step(&c->a, &in, &c->out);
}

static void fa_direct_run(void *vctx, uint32_t i)
{
    fa_ctx_t *c = vctx;
    fa_direct(c, i);
    hf_bench_consume((double)c->thr.cmd[0].thrust_N);
}

static void fa_facade_run(void *vctx, uint32_t i)
{
    fa_ctx_t *c = vctx;
    fa_facade(c, i);
    hf_bench_consume((double)c->out.thr.cmd[0].thrust_N);
}

/// Both paths on every demand: f, thrust, angle and speed bit for bit equal; and the facade's
/// tau_achieved is T f within rounding (an independent product here).
static int fa_check(void *vctx, char *note, size_t cap)
{
    fa_ctx_t *c = vctx;
    const uint32_t n = c->rov ? HF_BP_ROV_NTAU : HF_BP_TANKER_NTAU;
    int diff = 0;
    double dtau = 0.0;
    for (uint32_t k = 0; k < n; ++k) {
        fa_direct(c, k);
        fa_facade(c, k);
        diff += memcmp(c->f, c->out.f, sizeof c->f) != 0;
        for (uint32_t t = 0; t < c->vessel.n_thrusters; ++t) {
            const hf_thr_cmd_t *a = &c->thr.cmd[t], *b = &c->out.thr.cmd[t];
            diff += a->thrust_N != b->thrust_N || a->angle_rad != b->angle_rad ||
                    a->speed_rps != b->speed_rps || a->flags != b->flags;
        }
        for (uint32_t r = 0; r < 3; ++r) {
            double s = 0.0, scale = 1.0;
            for (uint32_t j = 0; j < c->cm.m; ++j) {
                s += (double)c->cm.t[r][j] * (double)c->out.f[j];
                scale = fmax(scale, fabs((double)c->cm.t[r][j]) * fabs((double)c->out.f[j]));
            }
            dtau = fmax(dtau, fabs(s - (double)c->out.tau_achieved[r]) / scale);
        }
    }
    snprintf(note, cap,
             "facade vs direct: %d differing values over %u demands; rel|T f - tau_achieved| %.1e",
             diff, (unsigned)n, dtau);
    return diff == 0 && dtau <= (HF_REAL_IS_FLOAT ? 1e-5 : 1e-12) ? 0 : 1;
}

// ---- the table ---------------------------------------------------------------------------------

// clang-format off
#define IR_2X(base) {{base, HF_BENCH_TARGET_RATIO_MAX, HF_BENCH_METRIC_IR, 2.0}}
#define INFO(base) {{base, HF_BENCH_TARGET_NONE, HF_BENCH_METRIC_IR, 0.0}}
#define FASTER(base, x) {base, HF_BENCH_TARGET_SPEEDUP_MIN, HF_BENCH_METRIC_NS, x}
#define FASTER_IR(base, x) {base, HF_BENCH_TARGET_SPEEDUP_MIN, HF_BENCH_METRIC_IR, x}
#define INFO1(base) {base, HF_BENCH_TARGET_NONE, HF_BENCH_METRIC_IR, 0.0}
// clang-format on

#define R HF_BENCH_REAL
static const hf_bench_case_t cases[] = {
    {"walsh4." R ".healthy", "ROV X layout, hf_walsh_alloc (eq. 13 hot path), 64 demands",
     walsh_setup, walsh_run, walsh_check, &wk_healthy, IR_2X("dense43." R ".healthy")},
    {"walsh4." R ".failed", "as walsh4." R ".healthy with thruster 3 failed (null space, eq. 16)",
     walsh_setup, walsh_run, walsh_check, &wk_failed, IR_2X("dense43." R ".failed")},
    {"walsh4." R ".nominal", "hf_walsh_alloc_nominal: eq. 13 only, no mode dispatch", walsh_setup,
     walsh_nominal_run, walsh_check, &wk_healthy, INFO("dense43." R ".healthy")},
    {"walsh4." R ".step.healthy", "hf_walsh_step: NaN check, clamp, achieved tau, counters",
     walsh_setup, walsh_step_run, walsh_step_check, &wk_healthy, INFO("dense43." R ".healthy")},
    {"walsh4." R ".step.failed", "hf_walsh_step with thruster 3 failed", walsh_setup,
     walsh_step_run, walsh_step_check, &wk_failed, INFO("dense43." R ".failed")},
#if !HF_REAL_IS_FLOAT
    {"walsh4.q31.healthy", "hf_walsh_alloc_q31: shifts, additions, sign masks", walsh_setup,
     walsh_q31_run, walsh_q31_check, &wk_healthy, IR_2X("dense43.q31.healthy")},
    {"walsh4.q31.failed", "hf_walsh_alloc_q31 with thruster 3 failed", walsh_setup, walsh_q31_run,
     walsh_q31_check, &wk_failed, IR_2X("dense43.q31.failed")},
    {"walsh4.q31.step.healthy", "hf_walsh_step_q31: + clamp + achieved tau", walsh_setup,
     walsh_q31_step_run, walsh_q31_step_check, &wk_healthy, INFO("dense43.q31.healthy")},
    {"walsh4.q31.step.failed", "hf_walsh_step_q31 with thruster 3 failed", walsh_setup,
     walsh_q31_step_run, walsh_q31_step_check, &wk_failed, INFO("dense43.q31.failed")},
#endif
    {"minpower." R ".free",
     "tanker, hf_minpower_step, all ready, no active constraint",
     mp_setup,
     mp_run,
     mp_check,
     &mk_free,
     {FASTER_IR("gsl.wpinv.tanker.free", 20.0), FASTER("gsl.wpinv.tanker.free", 20.0)}},
    {"minpower." R ".free.eq", "tanker, hf_minpower_solve_eq (closed form eq. 23 only)", mp_setup,
     mp_eq_run, mp_eq_check, &mk_free, INFO("gsl.wpinv.tanker.free")},
    {"minpower." R ".rudder",
     "tanker, hf_minpower_step, rudder-limited demands",
     mp_setup,
     mp_run,
     mp_check,
     &mk_rudder,
     {FASTER_IR("slsqp.tanker.rudder", 100.0), INFO1("gsl.wpinv.tanker.rudder")}},
    {"minpower." R ".saturated",
     "tanker, hf_minpower_step, saturating (feasible) demands",
     mp_setup,
     mp_run,
     mp_check,
     &mk_sat,
     {FASTER_IR("slsqp.tanker.saturated", 100.0), INFO1("gsl.wpinv.tanker.saturated")}},
    {"alloc." R ".tanker_free.direct",
     "tanker: hf_minpower_step + hf_thrmap_step called directly (the tick before hf_alloc.h)",
     fa_setup, fa_direct_run, fa_check, &fa_tanker, INFO("minpower." R ".free")},
    {"alloc." R ".tanker_free.facade", "tanker: the same through hf_alloc_step", fa_setup,
     fa_facade_run, fa_check, &fa_tanker, INFO("alloc." R ".tanker_free.direct")},
    {"alloc." R ".rov.direct",
     "ROV: hf_walsh_step + hf_thrmap_step called directly (the tick before hf_alloc.h)", fa_setup,
     fa_direct_run, fa_check, &fa_rov, INFO("walsh4." R ".step.healthy")},
    {"alloc." R ".rov.facade", "ROV: the same through hf_alloc_step", fa_setup, fa_facade_run,
     fa_check, &fa_rov, INFO("alloc." R ".rov.direct")},
};

HF_BENCH_MAIN(cases)
