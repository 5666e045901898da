/// @file bench_baselines.c
/// Allocation baselines (baselines.h) on the problems of alloc_problems.h:
///  - dense43.<type>.<healthy|failed>: f = P tau with the ROV's precomputed 4x3 pseudo-inverse
///    (double and float in their own variants, Q31 in the double variant);
///  - gsl.wpinv.tanker.<class>: GSL SVD weighted pseudo-inverse from scratch on every call;
///  - slsqp.tanker.<rudder|saturated>: NLopt SLSQP on the full constrained problem, cold start.
/// The allocators themselves are timed in bench_alloc.c against these names.
#include <math.h>
#include <stdio.h>

#include "alloc_problems.h"
#include "hf_bench.h"

static hf_bp_rov_t rov;
static int rov_ready;

static int rov_setup(void)
{
    if (!rov_ready) {
        hf_bp_rov_init(&rov);
        rov_ready = 1;
    }
    return 0;
}

// ---- dense 4x3, double / float -----------------------------------------------------------------

typedef struct {
    uint32_t failed; ///< thruster removed from P (4: none)
    double p[4][3];
    float pf[4][3];
    float tauf[HF_BP_ROV_NTAU][3];
} dense_ctx_t;

static dense_ctx_t dense_healthy = {4u, {{0}}, {{0}}, {{0}}};
static dense_ctx_t dense_failed = {HF_BP_ROV_FAILED, {{0}}, {{0}}, {{0}}};

static int dense_setup(void *vctx)
{
    dense_ctx_t *c = vctx;
    rov_setup();
    if (hf_bp_rov_pinv(&rov, c->failed, c->p) != 0) {
        return -1;
    }
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 3; ++j) {
            c->pf[i][j] = (float)c->p[i][j];
        }
    }
    for (int k = 0; k < HF_BP_ROV_NTAU; ++k) {
        for (int j = 0; j < 3; ++j) {
            c->tauf[k][j] = (float)rov.tau[k][j];
        }
    }
    return 0;
}

#if !HF_REAL_IS_FLOAT
static void dense_run_f64(void *vctx, uint32_t i)
{
    const dense_ctx_t *c = vctx;
    double f[4];
    hf_bl_dense43_f64(c->p, rov.tau[i % HF_BP_ROV_NTAU], f);
    hf_bench_consume(f[0]);
}
#else
static void dense_run_f32(void *vctx, uint32_t i)
{
    const dense_ctx_t *c = vctx;
    float f[4];
    hf_bl_dense43_f32(c->pf, c->tauf[i % HF_BP_ROV_NTAU], f);
    hf_bench_consume((double)f[0]);
}
#endif

/// Worst |T f - tau| / |tau|_inf over the table and |f_failed|, in the case's own type.
static int dense_check(void *vctx, char *note, size_t cap)
{
    const dense_ctx_t *c = vctx;
    double worst = 0.0, fail_abs = 0.0;
    for (int k = 0; k < HF_BP_ROV_NTAU; ++k) {
        double f[4];
#if HF_REAL_IS_FLOAT
        float ff[4];
        hf_bl_dense43_f32(c->pf, c->tauf[k], ff);
        for (int i = 0; i < 4; ++i) {
            f[i] = (double)ff[i];
        }
#else
        hf_bl_dense43_f64(c->p, rov.tau[k], f);
#endif
        for (int r = 0; r < 3; ++r) {
            double s = -rov.tau[k][r];
            for (int i = 0; i < 4; ++i) {
                s += rov.t[r][i] * f[i];
            }
            worst = fmax(worst, fabs(s) / 1000.0);
        }
        if (c->failed < 4) {
            fail_abs = fmax(fail_abs, fabs(f[c->failed]));
        }
    }
    const double tol = HF_REAL_IS_FLOAT ? 1e-5 : 1e-12;
    snprintf(note, cap, "max|T f - tau|/1000 N = %.2e, |f_failed| = %.1e", worst, fail_abs);
    return worst <= tol && fail_abs <= tol * 1000.0 ? 0 : 1;
}

// ---- dense 4x3, Q31 ----------------------------------------------------------------------------

#if !HF_REAL_IS_FLOAT
/// Q31 scaling as in docs/walsh.md: f_q = f / f_full, tau_q_j = tau_j / cap_j with
/// cap_j = sum_i |T_ji| f_full (the largest |tau_j| the layout gives in axis j alone).
typedef struct {
    uint32_t failed;
    int shift;
    int32_t p[4][3];
    int32_t tau[HF_BP_ROV_NTAU][3];
    double cap[3], f_full;
    double pd[4][3];
} dense_q31_ctx_t;

static dense_q31_ctx_t dq31_healthy = {4u, 0, {{0}}, {{0}}, {0}, 0, {{0}}};
static dense_q31_ctx_t dq31_failed = {HF_BP_ROV_FAILED, 0, {{0}}, {{0}}, {0}, 0, {{0}}};

static int32_t to_q31(double x)
{
    const double v = nearbyint(x * 2147483648.0);
    return v >= 2147483647.0 ? INT32_MAX : (v <= -2147483648.0 ? INT32_MIN : (int32_t)v);
}

static int dense_q31_setup(void *vctx)
{
    dense_q31_ctx_t *c = vctx;
    rov_setup();
    if (hf_bp_rov_pinv(&rov, c->failed, c->pd) != 0) {
        return -1;
    }
    c->f_full = rov.max_N;
    for (int r = 0; r < 3; ++r) {
        c->cap[r] = 0.0;
        for (int i = 0; i < 4; ++i) {
            c->cap[r] += fabs(rov.t[r][i]) * c->f_full;
        }
    }
    // Normalised P (f_q = Pn tau_q) and the smallest post-shift with |Pn| < 2^shift.
    double pn[4][3], pmax = 0.0;
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 3; ++j) {
            pn[i][j] = c->pd[i][j] * c->cap[j] / c->f_full;
            pmax = fmax(pmax, fabs(pn[i][j]));
        }
    }
    c->shift = 0;
    while (pmax >= ldexp(1.0, c->shift) * (1.0 - 1e-12) && c->shift < 30) {
        c->shift++;
    }
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 3; ++j) {
            c->p[i][j] = to_q31(ldexp(pn[i][j], -c->shift));
        }
    }
    for (int k = 0; k < HF_BP_ROV_NTAU; ++k) {
        for (int j = 0; j < 3; ++j) {
            c->tau[k][j] = to_q31(rov.tau[k][j] / c->cap[j]);
        }
    }
    return 0;
}

static void dense_q31_run(void *vctx, uint32_t i)
{
    const dense_q31_ctx_t *c = vctx;
    int32_t f[4];
    hf_bl_dense43_q31(c->p, c->shift, c->tau[i % HF_BP_ROV_NTAU], f);
    hf_bench_consume((double)f[0]);
}

/// Worst |f_q - f_ref| in LSB against the double reference P tau (saturated to Q31).
static int dense_q31_check(void *vctx, char *note, size_t cap)
{
    const dense_q31_ctx_t *c = vctx;
    double worst = 0.0;
    for (int k = 0; k < HF_BP_ROV_NTAU; ++k) {
        int32_t f[4];
        hf_bl_dense43_q31(c->p, c->shift, c->tau[k], f);
        for (int i = 0; i < 4; ++i) {
            double ref = 0.0;
            for (int j = 0; j < 3; ++j) {
                ref += c->pd[i][j] * ((double)c->tau[k][j] / 2147483648.0) * c->cap[j];
            }
            const double ref_q =
                fmax(fmin(ref / c->f_full * 2147483648.0, 2147483647.0), -2147483648.0);
            worst = fmax(worst, fabs((double)f[i] - ref_q));
        }
    }
    snprintf(note, cap, "max|f_q - f_ref| = %.0f LSB (post-shift %d)", worst, c->shift);
    return worst <= (double)(8 << c->shift) ? 0 : 1;
}

// ---- tanker: GSL and SLSQP (double variant only: the baselines are double) --------------------

static hf_bp_tanker_t tanker;

typedef struct {
    hf_bp_class_t cls;
    double f[HF_BL_MAX_COLS];
} tanker_ctx_t;

static tanker_ctx_t tk_free = {HF_BP_FREE, {0}};
static tanker_ctx_t tk_rudder = {HF_BP_RUDDER, {0}};
static tanker_ctx_t tk_sat = {HF_BP_SATURATED, {0}};

static int tanker_setup(void *vctx)
{
    (void)vctx;
    return hf_bp_tanker_init(&tanker);
}

static void gsl_run(void *vctx, uint32_t i)
{
    tanker_ctx_t *c = vctx;
    hf_bl_wpinv_solve(&tanker.gsl, tanker.tau[c->cls][i % HF_BP_TANKER_NTAU], c->f);
    hf_bench_consume(c->f[0]);
}

static int gsl_check(void *vctx, char *note, size_t cap)
{
    tanker_ctx_t *c = vctx;
    double worst = 0.0, umax = 0.0, rmax = 0.0;
    for (int k = 0; k < HF_BP_TANKER_NTAU; ++k) {
        const double *tau = tanker.tau[c->cls][k];
        if (hf_bl_wpinv_solve(&tanker.gsl, tau, c->f) != 0) {
            snprintf(note, cap, "GSL SVD failed");
            return 1;
        }
        worst = fmax(worst, hf_bl_slsqp_residual(&tanker.slsqp, tau, c->f));
        double u, r;
        hf_bp_tanker_usage(&tanker, c->f, &u, &r);
        umax = fmax(umax, u);
        rmax = fmax(rmax, r);
    }
    snprintf(note, cap, "max rel |T f - tau| = %.1e; unconstrained: max util %.2f, rudder %.1f deg",
             worst, umax, rmax);
    return worst <= 1e-12 ? 0 : 1;
}

static void slsqp_run(void *vctx, uint32_t i)
{
    tanker_ctx_t *c = vctx;
    hf_bench_consume(
        hf_bl_slsqp_solve(&tanker.slsqp, tanker.tau[c->cls][i % HF_BP_TANKER_NTAU], c->f));
}

static int slsqp_check(void *vctx, char *note, size_t cap)
{
    tanker_ctx_t *c = vctx;
    double worst = 0.0, umax = 0.0, rmax = 0.0;
    int evals_max = 0;
    for (int k = 0; k < HF_BP_TANKER_NTAU; ++k) {
        const double *tau = tanker.tau[c->cls][k];
        const double cost = hf_bl_slsqp_solve(&tanker.slsqp, tau, c->f);
        if (!isfinite(cost)) {
            snprintf(note, cap, "SLSQP failed (nlopt %d) on demand %d", tanker.slsqp.last_result,
                     k);
            return 1;
        }
        evals_max = tanker.slsqp.last_evals > evals_max ? tanker.slsqp.last_evals : evals_max;
        worst = fmax(worst, hf_bl_slsqp_residual(&tanker.slsqp, tau, c->f));
        double u, r;
        hf_bp_tanker_usage(&tanker, c->f, &u, &r);
        umax = fmax(umax, u);
        rmax = fmax(rmax, r);
    }
    snprintf(note, cap, "max rel |T f - tau| = %.1e, max util %.6f, rudder %.4f deg, <= %d evals",
             worst, umax, rmax, evals_max);
    return worst <= 1e-9 && umax <= 1.0 + 1e-9 && rmax <= 35.0 + 1e-6 ? 0 : 1;
}
#endif

// ---- the table ---------------------------------------------------------------------------------

static const hf_bench_case_t cases[] = {
#if !HF_REAL_IS_FLOAT
    {"dense43.f64.healthy",
     "ROV X layout, f = P tau, P = pinv(T) 4x3 precomputed, double",
     dense_setup,
     dense_run_f64,
     dense_check,
     &dense_healthy,
     {{0}}},
    {"dense43.f64.failed",
     "as dense43.f64.healthy, P = pinv(T) with thruster 3 removed",
     dense_setup,
     dense_run_f64,
     dense_check,
     &dense_failed,
     {{0}}},
    {"dense43.q31.healthy",
     "Q31 f = P tau (int64 accumulator, post-shift), healthy P",
     dense_q31_setup,
     dense_q31_run,
     dense_q31_check,
     &dq31_healthy,
     {{0}}},
    {"dense43.q31.failed",
     "Q31 f = P tau, P with thruster 3 removed",
     dense_q31_setup,
     dense_q31_run,
     dense_q31_check,
     &dq31_failed,
     {{0}}},
    {"gsl.wpinv.tanker.free",
     "tanker, GSL SVD of (T W^-1/2)^T from scratch per call, no-constraint demands",
     tanker_setup,
     gsl_run,
     gsl_check,
     &tk_free,
     {{0}}},
    {"gsl.wpinv.tanker.rudder",
     "as gsl.wpinv.tanker.free, rudder-limited demands (unconstrained)",
     tanker_setup,
     gsl_run,
     gsl_check,
     &tk_rudder,
     {{0}}},
    {"gsl.wpinv.tanker.saturated",
     "as gsl.wpinv.tanker.free, saturating demands (unconstrained)",
     tanker_setup,
     gsl_run,
     gsl_check,
     &tk_sat,
     {{0}}},
    {"slsqp.tanker.rudder",
     "tanker, NLopt SLSQP cold start: bounds, thrust circles, rudder cone; rudder demands",
     tanker_setup,
     slsqp_run,
     slsqp_check,
     &tk_rudder,
     {{0}}},
    {"slsqp.tanker.saturated",
     "as slsqp.tanker.rudder, saturating demands",
     tanker_setup,
     slsqp_run,
     slsqp_check,
     &tk_sat,
     {{0}}},
#else
    {"dense43.f32.healthy",
     "ROV X layout, f = P tau, P = pinv(T) 4x3 precomputed, float",
     dense_setup,
     dense_run_f32,
     dense_check,
     &dense_healthy,
     {{0}}},
    {"dense43.f32.failed",
     "as dense43.f32.healthy, P with thruster 3 removed",
     dense_setup,
     dense_run_f32,
     dense_check,
     &dense_failed,
     {{0}}},
#endif
};

HF_BENCH_MAIN(cases)
