/// @file test_minpower.c
/// Minimum-power allocation ([DP-tanker] eq. 19-25, rudder procedure of section 4) against
/// independent references from tests/ref/gen_minpower.py: the full KKT system (eq. 22) in
/// numpy, SLSQP optima with the rudder cone, SLSQP feasibility margins. Plus property tests
/// over 10k+ random demands and readiness masks, failures, bad input, under-actuation.
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hf_geometry.h"
#include "hf_linalg.h"
#include "hf_math.h"
#include "hf_minpower.h"
#include "minpower_ref.h"

#if HF_REAL_IS_FLOAT
#define TOL_F    2e-4 /* relative to the largest rating (1.5 MN): 300 N */
#define TOL_TAU  1e-4 /* |T f - tau| relative to the capacity scale */
#define TOL_COST 1e-3
#else
#define TOL_F    1e-9
#define TOL_TAU  1e-9
#define TOL_COST 1e-9
#endif

/* Capacity scale of tau for the residual checks: N, N, N m. */
static const double TAU_SCALE[3] = {1.5e6, 1.5e6, 1.5e6 * 135.0};

static void make_vessel(hf_vessel_t *v, const mpref_thr_t *t, uint32_t n)
{
    memset(v, 0, sizeof(*v));
    v->n_thrusters = n;
    for (uint32_t i = 0; i < n; ++i) {
        hf_thruster_cfg_t *c = &v->thr[i];
        c->id = t[i].id;
        c->type = (hf_thruster_type_t)t[i].type;
        c->x_m = (hf_real_t)t[i].x;
        c->y_m = (hf_real_t)t[i].y;
        c->direction_rad = (hf_real_t)t[i].dir;
        c->max_fwd_N = (hf_real_t)t[i].fwd;
        c->max_rev_N = (hf_real_t)t[i].rev;
        c->k_thrust_N_s2 = (hf_real_t)t[i].k;
        c->angle_min_rad = (hf_real_t)t[i].amin;
        c->angle_max_rad = (hf_real_t)t[i].amax;
        c->angle_rate_rad_s = HF_R(0.1);
        c->speed_rate_rps_s = HF_R(0.1);
        c->power_group = t[i].group;
    }
}

static void tanker(hf_vessel_t *v)
{
    make_vessel(v, mpref_tanker, MPREF_TANKER_N);
}

static void set_tau(hf_real_t tau[3], const double src[3])
{
    tau[0] = (hf_real_t)src[0];
    tau[1] = (hf_real_t)src[1];
    tau[2] = (hf_real_t)src[2];
}

/* max_i |(T f - tau)_i| / TAU_SCALE_i, computed in double from the SI T of the allocator. */
static double residual(const hf_minpower_t *mp, const hf_real_t *f, const hf_real_t tau[3])
{
    double worst = 0.0;
    for (uint32_t r = 0; r < 3; ++r) {
        double s = 0.0;
        for (uint32_t j = 0; j < mp->T.m; ++j) {
            s += (double)mp->T.t[r][j] * (double)f[j];
        }
        const double e = fabs(s - (double)tau[r]) / TAU_SCALE[r];
        worst = e > worst ? e : worst;
    }
    return worst;
}

/* Every limit of every thruster, with a relative slack; failed ones exactly zero. */
static int limits_ok(const hf_vessel_t *v, const hf_cfgmat_t *T, const hf_real_t *f,
                     hf_mask_t ready, char *why, size_t nwhy)
{
    const double slack = 1.0 + 1e-6;
    for (uint32_t i = 0; i < v->n_thrusters; ++i) {
        const hf_thruster_cfg_t *c = &v->thr[i];
        const uint32_t j = T->thr_col[i];
        const double fx = (double)f[j];
        const double fy = T->thr_ncol[i] == 2U ? (double)f[j + 1U] : 0.0;
        if (!isfinite(fx) || !isfinite(fy)) {
            snprintf(why, nwhy, "thr %u non-finite", i);
            return 0;
        }
        if (((ready >> i) & 1U) == 0U) {
            if (fx != 0.0 || fy != 0.0) {
                snprintf(why, nwhy, "failed thr %u not zero: %g %g", i, fx, fy);
                return 0;
            }
            continue;
        }
        if (T->thr_ncol[i] == 1U) {
            if (fx > (double)c->max_fwd_N * slack || fx < -(double)c->max_rev_N * slack) {
                snprintf(why, nwhy, "tunnel %u out of limits: %g", i, fx);
                return 0;
            }
            continue;
        }
        const double mag = hypot(fx, fy);
        if (c->type == HF_THR_AZIMUTH && mag > (double)c->max_fwd_N * slack) {
            snprintf(why, nwhy, "azimuth %u magnitude %g", i, mag);
            return 0;
        }
        if (c->type == HF_THR_MAIN_RUDDER) {
            if (fx < 0.0) {
                if (fabs(fy) > 1e-9 * (double)c->max_fwd_N || -fx > (double)c->max_rev_N * slack) {
                    snprintf(why, nwhy, "main astern %g %g", fx, fy);
                    return 0;
                }
            } else {
                const double a = atan2(fy, fx);
                if (mag > (double)c->max_fwd_N * slack ||
                    (mag > 1e-6 && (a > (double)c->angle_max_rad + 1e-5 ||
                                    a < (double)c->angle_min_rad - 1e-5))) {
                    snprintf(why, nwhy, "main fwd mag %g angle %g deg", mag, a * 57.29578);
                    return 0;
                }
            }
        }
    }
    return 1;
}

/* ---- linear algebra helpers -------------------------------------------------------------- */

static void test_linalg__cholesky_solves_spd_system(void **state)
{
    (void)state;
    const hf_mat3_t a = {{{HF_R(4.0), HF_R(2.0), HF_R(0.6)},
                          {HF_R(2.0), HF_R(5.0), HF_R(1.0)},
                          {HF_R(0.6), HF_R(1.0), HF_R(3.0)}}};
    const hf_real_t xt[3] = {HF_R(1.0), HF_R(-2.0), HF_R(0.5)};
    hf_real_t b[3];
    hf_real_t x[3];
    hf_mat3_t l;
    hf_mat3_vec(&a, xt, b);
    assert_int_equal(hf_chol3_factor(&a, HF_R(1e-12), &l), HF_OK);
    hf_chol3_solve(&l, b, x);
    for (int i = 0; i < 3; ++i) {
        assert_true(fabs((double)(x[i] - xt[i])) < 1e-5);
    }
    const hf_mat3_t sing = {{{HF_R(1.0), HF_R(1.0), HF_R(0.0)},
                             {HF_R(1.0), HF_R(1.0), HF_R(0.0)},
                             {HF_R(0.0), HF_R(0.0), HF_R(1.0)}}};
    assert_int_equal(hf_chol3_factor(&sing, HF_R(1e-6), &l), HF_E_SINGULAR);
}

static void test_linalg__pinv_of_rank2_matrix_is_moore_penrose(void **state)
{
    (void)state;
    /* a = u u^T + 2 v v^T with u, v orthonormal: rank 2, pinv = u u^T + v v^T / 2. */
    const double u[3] = {0.6, 0.8, 0.0};
    const double v[3] = {0.0, 0.0, 1.0};
    hf_mat3_t a;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            a.m[i][j] = (hf_real_t)(u[i] * u[j] + 2.0 * v[i] * v[j]);
        }
    }
    hf_mat3_t p;
    assert_int_equal(hf_sym3_pinv(&a, HF_R(1e-5), &p), 2);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            const double ref = u[i] * u[j] + 0.5 * v[i] * v[j];
            assert_true(fabs((double)p.m[i][j] - ref) < 1e-5);
        }
    }
}

/* ---- geometry and KKT references -------------------------------------------------------- */

static void test_minpower__tanker_T_matches_reference(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_cfgmat_t T;
    tanker(&v);
    assert_int_equal(hf_cfgmat_build(&T, &v), HF_OK);
    assert_int_equal(T.m, MPREF_TANKER_M);
    for (uint32_t r = 0; r < 3; ++r) {
        for (uint32_t j = 0; j < T.m; ++j) {
            assert_true(fabs((double)T.t[r][j] - mpref_tanker_T[r][j]) < 1e-5);
        }
    }
}

static double f_err(const hf_real_t *f, const double *ref, uint32_t m)
{
    double e = 0.0;
    for (uint32_t j = 0; j < m; ++j) {
        const double d = fabs((double)f[j] - ref[j]) / 1.5e6;
        e = d > e ? d : e;
    }
    return e;
}

static void test_minpower__closed_form_equals_full_kkt_tanker(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_minpower_t mp;
    hf_minpower_output_t out;
    tanker(&v);
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_OK);
    double worst = 0.0;
    for (uint32_t k = 0; k < MPREF_NKKT; ++k) {
        hf_real_t tau[3];
        set_tau(tau, mpref_tk_tau[k]);
        hf_minpower_solve_eq(&mp, tau, 0x3FU, &out);
        assert_int_equal(out.flags, 0);
        const double e = f_err(out.f, mpref_tk_f[k], MPREF_TANKER_M);
        worst = e > worst ? e : worst;
    }
    printf("  tanker KKT: %d demands, max |f - f_kkt| / 1.5 MN = %.3g\n", MPREF_NKKT, worst);
    assert_true(worst < TOL_F);
}

static void test_minpower__closed_form_equals_full_kkt_fig2(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_minpower_t mp;
    hf_minpower_output_t out;
    make_vessel(&v, mpref_fig2, MPREF_FIG2_N);
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_OK);
    double worst = 0.0;
    for (uint32_t k = 0; k < MPREF_NKKT; ++k) {
        hf_real_t tau[3];
        set_tau(tau, mpref_f2_tau[k]);
        hf_minpower_solve_eq(&mp, tau, 0x3U, &out);
        const double e = f_err(out.f, mpref_f2_f[k], MPREF_FIG2_M);
        worst = e > worst ? e : worst;
        assert_true(residual(&mp, out.f, tau) < TOL_TAU);
    }
    printf("  Fig. 2 KKT: %d demands, max |f - f_kkt| / 1.5 MN = %.3g\n", MPREF_NKKT, worst);
    assert_true(worst < TOL_F);
}

static void test_minpower__step_equals_kkt_when_no_limit_is_active(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_minpower_t mp;
    hf_minpower_output_t out;
    tanker(&v);
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_OK);
    uint32_t n = 0;
    for (uint32_t set = 0; set < 2; ++set) {
        for (uint32_t k = 0; k < MPREF_NKKT; ++k) {
            const uint8_t inside = set == 0 ? mpref_tk_inside[k] : mpref_sm_inside[k];
            if (!inside) {
                continue;
            }
            hf_real_t tau[3];
            set_tau(tau, set == 0 ? mpref_tk_tau[k] : mpref_sm_tau[k]);
            hf_minpower_step(&mp, tau, 0x3FU, &out);
            assert_int_equal(out.flags, 0);
            assert_int_equal(out.passes, 1);
            assert_int_equal(out.iterations, 1);
            assert_true(f_err(out.f, set == 0 ? mpref_tk_f[k] : mpref_sm_f[k], 9) < TOL_F);
            ++n;
        }
    }
    printf("  %u demands inside all limits: step() == KKT, 1 iteration each\n", n);
    assert_true(n >= 20);
}

static void test_minpower__power_group_failure_matches_reduced_kkt(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_minpower_t mp;
    hf_minpower_output_t out;
    tanker(&v);
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_OK);
    const hf_mask_t g1 = hf_vessel_group_mask(&v, 1);
    assert_int_equal(g1, 0x5U); /* No.1 and No.3 */
    const hf_mask_t ready = 0x3FU & ~g1;
    double worst = 0.0;
    for (uint32_t k = 0; k < MPREF_NKKT; ++k) {
        hf_real_t tau[3];
        set_tau(tau, mpref_g1_tau[k]);
        hf_minpower_solve_eq(&mp, tau, ready, &out);
        const double e = f_err(out.f, mpref_g1_f[k], MPREF_TANKER_M);
        worst = e > worst ? e : worst;
        /* The failed columns are exactly zero, also through step(). */
        assert_true(out.f[0] == HF_R(0.0) && out.f[2] == HF_R(0.0) && out.f[3] == HF_R(0.0));
        hf_minpower_step(&mp, tau, ready, &out);
        assert_true(out.f[0] == HF_R(0.0) && out.f[2] == HF_R(0.0) && out.f[3] == HF_R(0.0));
    }
    assert_true(worst < TOL_F);
}

/* ---- rudder ------------------------------------------------------------------------------ */

static void test_minpower__rudder_free_variant_is_optimal_and_beats_paper_procedure(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_minpower_t paper;
    hf_minpower_t freev;
    hf_minpower_config_t cs;
    hf_minpower_config_t cf;
    hf_minpower_output_t os;
    hf_minpower_output_t of;
    tanker(&v);
    hf_minpower_config_default(&cs);
    hf_minpower_config_default(&cf);
    cs.rudder_mode = HF_MP_RUDDER_PAPER;
    cf.rudder_mode = HF_MP_RUDDER_FREE;
    assert_int_equal(hf_minpower_init(&paper, &v, &cs), HF_OK);
    assert_int_equal(hf_minpower_init(&freev, &v, &cf), HF_OK);
    double sum_s = 0.0;
    double sum_f = 0.0;
    double worst_f = 0.0;
    double worst_s = 0.0;
    printf("  case   cost_opt(SLSQP)  paper/opt   free/opt\n");
    for (uint32_t k = 0; k < MPREF_NRUD; ++k) {
        hf_real_t tau[3];
        set_tau(tau, mpref_rud_tau[k]);
        hf_minpower_step(&paper, tau, 0x3FU, &os);
        hf_minpower_step(&freev, tau, 0x3FU, &of);
        const double opt = mpref_rud_opt_cost[k];
        const double rs = (double)os.cost / opt;
        const double rf = (double)of.cost / opt;
        if (k < 8) {
            printf("  %4u   %14.6f  %8.5f  %9.6f\n", k, opt, rs, rf);
        }
        sum_s += rs;
        sum_f += rf;
        worst_f = rf > worst_f ? rf : worst_f;
        worst_s = rs > worst_s ? rs : worst_s;
        /* Both meet the demand, both set the rudder flag, both respect the limits. */
        assert_true((of.flags & HF_MP_FLAG_RUDDER_LIMIT) != 0U);
        assert_true((os.flags & HF_MP_FLAG_RUDDER_LIMIT) != 0U);
        assert_true((of.flags & HF_MP_FLAG_INFEASIBLE) == 0U);
        assert_true((os.flags & HF_MP_FLAG_INFEASIBLE) == 0U);
        assert_true(residual(&freev, of.f, tau) < TOL_TAU);
        assert_true(residual(&paper, os.f, tau) < TOL_TAU);
        char why[96];
        assert_true(limits_ok(&v, &freev.T, of.f, 0x3FU, why, sizeof why));
        assert_true(limits_ok(&v, &paper.T, os.f, 0x3FU, why, sizeof why));
        /* The free variant within 1 % of the true constrained optimum (and not below it). */
        assert_true(rf <= 1.01);
        assert_true(rf >= 1.0 - 1e-6 - TOL_COST);
        /* The free variant never costs more than the paper procedure. */
        assert_true((double)of.cost <= (double)os.cost * (1.0 + TOL_COST));
        /* The C paper procedure equals the independent numpy version of it. */
        assert_true(fabs((double)os.cost - mpref_rud_seed_cost[k]) <=
                    TOL_COST * mpref_rud_seed_cost[k] + 1e-9);
        /* No.6 sits exactly on a rudder limit in the free variant. */
        const double a = atan2((double)of.f[8], (double)of.f[7]);
        assert_true(fabs(fabs(a) - (double)v.thr[5].angle_max_rad) < 1e-4);
    }
    printf("  %d rudder-limited demands: mean cost/opt paper %.5f (worst %.5f), free %.7f "
           "(worst %.7f)\n",
           MPREF_NRUD, sum_s / MPREF_NRUD, worst_s, sum_f / MPREF_NRUD, worst_f);
    assert_true(sum_s > sum_f); /* the paper procedure is measurably worse on average */
}

static void test_minpower__astern_thrust_only_along_minus_x(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_minpower_t mp;
    hf_minpower_output_t out;
    tanker(&v);
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_OK);
    const hf_real_t tau[3] = {HF_R(-8.0e5), HF_R(1.0e5), HF_R(2.0e6)};
    hf_minpower_step(&mp, tau, 0x3FU, &out);
    assert_true((out.flags & HF_MP_FLAG_ASTERN) != 0U);
    assert_true(out.f[7] < HF_R(0.0));
    assert_true(out.f[8] == HF_R(0.0));
    assert_true(residual(&mp, out.f, tau) < TOL_TAU);
    char why[96];
    assert_true(limits_ok(&v, &mp.T, out.f, 0x3FU, why, sizeof why));
}

/* ---- saturation, feasibility, priority ------------------------------------------------- */

static void test_minpower__feasible_demands_are_met_and_infeasible_flagged(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_minpower_t mp;
    hf_minpower_output_t out;
    tanker(&v);
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_OK);
    uint32_t n_feas = 0;
    uint32_t n_met = 0;
    uint32_t n_inf = 0;
    uint32_t n_flagged = 0;
    uint32_t n_sat = 0;
    for (uint32_t k = 0; k < MPREF_NFEAS; ++k) {
        hf_real_t tau[3];
        set_tau(tau, mpref_feas_tau[k]);
        hf_minpower_step(&mp, tau, 0x3FU, &out);
        char why[96];
        assert_true(limits_ok(&v, &mp.T, out.f, 0x3FU, why, sizeof why));
        if (mpref_feas_smax[k] >= 1.02) {
            ++n_feas;
            if ((out.flags & HF_MP_FLAG_INFEASIBLE) == 0U && residual(&mp, out.f, tau) < TOL_TAU) {
                ++n_met;
            } else {
                printf("  feasible (smax %.3f) not met: tau %.4g %.4g %.4g flags 0x%x\n",
                       mpref_feas_smax[k], mpref_feas_tau[k][0], mpref_feas_tau[k][1],
                       mpref_feas_tau[k][2], out.flags);
            }
            n_sat += (out.flags & HF_MP_FLAG_SATURATED) != 0U;
        } else if (mpref_feas_smax[k] <= 0.98) {
            ++n_inf;
            n_flagged += (out.flags & HF_MP_FLAG_INFEASIBLE) != 0U;
        }
    }
    printf("  feasible (SLSQP margin >= 2 %%): %u, met exactly: %u (%u with saturation)\n", n_feas,
           n_met, n_sat);
    printf("  infeasible (margin <= -2 %%): %u, flagged: %u\n", n_inf, n_flagged);
    assert_int_equal(n_flagged, n_inf);
    assert_true(n_met == n_feas);
}

static void test_minpower__infeasible_demand_keeps_yaw_then_sway(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_minpower_t mp;
    hf_minpower_output_t out;
    tanker(&v);
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_OK);
    uint32_t n_yaw = 0;
    uint32_t n_yaw_ok = 0;
    uint32_t n_yn = 0;
    uint32_t n_yn_ok = 0;
    for (uint32_t k = 0; k < MPREF_NFEAS; ++k) {
        if (mpref_feas_smax[k] > 0.98) {
            continue;
        }
        hf_real_t tau[3];
        set_tau(tau, mpref_feas_tau[k]);
        hf_minpower_step(&mp, tau, 0x3FU, &out);
        assert_true((out.flags & HF_MP_FLAG_INFEASIBLE) != 0U);
        const double en = fabs((double)(out.tau_achieved[2] - tau[2])) / TAU_SCALE[2];
        const double ey = fabs((double)(out.tau_achieved[1] - tau[1])) / TAU_SCALE[1];
        if (mpref_feas_smax_n[k] >= 1.02) {
            ++n_yaw;
            n_yaw_ok += en < TOL_TAU;
        }
        if (mpref_feas_smax_yn[k] >= 1.02) {
            ++n_yn;
            n_yn_ok += (en < TOL_TAU && ey < TOL_TAU);
        }
        /* The achieved tau is what T f gives. */
        assert_true(residual(&mp, out.f, out.tau_achieved) < TOL_TAU);
    }
    printf("  infeasible with yaw alone feasible: %u, yaw kept: %u\n", n_yaw, n_yaw_ok);
    printf("  infeasible with (0, Y, N) feasible: %u, sway and yaw kept: %u\n", n_yn, n_yn_ok);
    assert_true(n_yaw > 10);
    assert_int_equal(n_yaw_ok, n_yaw);
    assert_int_equal(n_yn_ok, n_yn);
}

/* Deterministic generator for the property test (xorshift64*). */
static uint64_t rng_state = 0x9E3779B97F4A7C15ULL;
static double urand(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (double)((rng_state * 2685821657736338717ULL) >> 11) * (1.0 / 9007199254740992.0);
}

static void test_minpower__random_demands_never_exceed_limits(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_minpower_t mp;
    hf_minpower_output_t out;
    tanker(&v);
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_OK);
    const uint32_t N = 12000;
    uint32_t n_met = 0;
    uint32_t n_inf = 0;
    uint32_t n_ua = 0;
    uint32_t max_it = 0;
    uint32_t max_pass = 0;
    for (uint32_t k = 0; k < N; ++k) {
        /* Demands up to about 1.7x the capacity; a random mask in one call out of four. */
        const hf_real_t tau[3] = {(hf_real_t)((2.0 * urand() - 1.0) * 2.6e6),
                                  (hf_real_t)((2.0 * urand() - 1.0) * 1.8e6),
                                  (hf_real_t)((2.0 * urand() - 1.0) * 2.4e8)};
        hf_mask_t ready = 0x3FU;
        if ((k & 3U) == 3U) {
            ready = (hf_mask_t)(urand() * 64.0) & 0x3FU;
        }
        hf_minpower_step(&mp, tau, ready, &out);
        char why[128] = "";
        if (!limits_ok(&v, &mp.T, out.f, ready, why, sizeof why)) {
            printf("  case %u mask 0x%x: %s\n", k, ready, why);
            fail();
        }
        for (uint32_t r = 0; r < 3; ++r) {
            assert_true(isfinite((double)out.tau_achieved[r]));
        }
        assert_true(isfinite((double)out.cost));
        if ((out.flags & HF_MP_FLAG_INFEASIBLE) == 0U) {
            /* Claimed met: it must be met. */
            assert_true(residual(&mp, out.f, tau) < TOL_TAU);
            ++n_met;
        } else {
            ++n_inf;
        }
        n_ua += (out.flags & HF_MP_FLAG_UNDERACTUATED) != 0U;
        max_it = out.iterations > max_it ? out.iterations : max_it;
        max_pass = out.passes > max_pass ? out.passes : max_pass;
    }
    printf("  %u random demands: met %u, infeasible %u, under-actuated %u; max iterations %u, "
           "max passes %u\n",
           N, n_met, n_inf, n_ua, max_it, max_pass);
    assert_true(n_met > 1000 && n_inf > 1000);
    assert_true(max_pass <= HF_MP_MAX_PASSES);
}

/* urand() on a caller's state (the same xorshift64* sequence from the same seed). */
static double urand_from(uint64_t *st)
{
    *st ^= *st >> 12;
    *st ^= *st << 25;
    *st ^= *st >> 27;
    return (double)((*st * 2685821657736338717ULL) >> 11) * (1.0 / 9007199254740992.0);
}

/* Power group 1 failed (No.1 + No.3), the demand of the tanker's worst single failure in closed
 * loop: (0, Y, N) is infeasible, so surge yields first and sway is cut; surge must then get back
 * what is still producible with yaw and the cut sway fixed (lexicographic priority), not stay at
 * zero (about 300 kN against the wind and current; with surge left at zero the ship drifts). */
static void
test_minpower__yielded_surge_gets_back_what_is_producible_after_yaw_and_sway(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_minpower_t mp;
    hf_minpower_output_t out;
    tanker(&v);
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_OK);
    const hf_mask_t ready = 0x3FU & ~hf_vessel_group_mask(&v, 1);
    const hf_real_t tau[3] = {HF_R(1.24e6), HF_R(-2.65e6), HF_R(-4.46e7)};
    hf_minpower_step(&mp, tau, ready, &out);
    char why[128] = "";
    if (!limits_ok(&v, &mp.T, out.f, ready, why, sizeof why)) {
        printf("  %s\n", why);
        fail();
    }
    printf("  group 1 failed, tau (1.24e6, -2.65e6, -4.46e7) -> (%.4g, %.4g, %.4g), %u passes, "
           "work %u\n",
           (double)out.tau_achieved[0], (double)out.tau_achieved[1], (double)out.tau_achieved[2],
           out.passes, out.work);
    assert_true((out.flags & HF_MP_FLAG_INFEASIBLE) != 0U);
    assert_true((out.flags & HF_MP_FLAG_BUDGET) == 0U);
    assert_true(fabs((double)(out.tau_achieved[2] - tau[2])) / TAU_SCALE[2] < TOL_TAU);
    assert_true((double)out.tau_achieved[0] >= 2.9e5);
    assert_true((double)out.tau_achieved[1] < 0.0);
    assert_true(residual(&mp, out.f, out.tau_achieved) < TOL_TAU);
    assert_true(out.passes <= HF_MP_MAX_PASSES);
}

/* Lexicographic priority as a property: over random infeasible demands (all thrusters, or power
 * group 1 failed), each axis gets, within the bisection resolution, the largest share of its
 * demand that a scan finds feasible with the higher-priority axes fixed at what was achieved
 * and the lower-priority ones at zero. The scan's feasibility oracle is an unbounded allocator
 * on the scanned demand (the first pass alone decides: a met demand). Resolution: 2^-8 of the
 * demand (the give-back; the partly kept axis has 2^-12). */
static void test_minpower__each_yielded_axis_gets_the_largest_feasible_share(void **state)
{
    (void)state;
    hf_vessel_t v;
    static hf_minpower_t mp;
    static hf_minpower_t ref;
    hf_minpower_output_t out;
    hf_minpower_output_t ro;
    tanker(&v);
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_OK);
    hf_minpower_config_t cu;
    hf_minpower_config_default(&cu);
    cu.work_budget = 0U;
    assert_int_equal(hf_minpower_init(&ref, &v, &cu), HF_OK);
    const uint8_t *prio = mp.cfg.priority;
    uint64_t s = 0x243F6A8885A308D3ULL;
    const uint32_t N = 160;
    const uint32_t GRID = 48;
    uint32_t n_inf = 0, n_checked = 0, n_given_back = 0, n_budget = 0;
    double worst_short = 0.0; /* max (best scanned - achieved) / |demand|, over the axes */
    for (uint32_t k = 0; k < N; ++k) {
        const hf_real_t tau[3] = {(hf_real_t)((2.0 * urand_from(&s) - 1.0) * 2.6e6),
                                  (hf_real_t)((2.0 * urand_from(&s) - 1.0) * 2.8e6),
                                  (hf_real_t)((2.0 * urand_from(&s) - 1.0) * 2.4e8)};
        const hf_mask_t ready =
            (k & 1U) ? (hf_mask_t)(0x3FU & ~hf_vessel_group_mask(&v, 1)) : (hf_mask_t)0x3FU;
        hf_minpower_step(&mp, tau, ready, &out);
        if ((out.flags & HF_MP_FLAG_INFEASIBLE) == 0U) {
            continue;
        }
        ++n_inf;
        if ((out.flags & HF_MP_FLAG_BUDGET) != 0U) {
            ++n_budget;
            continue;
        }
        char why[128] = "";
        assert_true(limits_ok(&v, &mp.T, out.f, ready, why, sizeof why));
        for (uint32_t p = 0; p < HF_DOF; ++p) {
            const uint32_t y = prio[p];
            if (fabs((double)tau[y]) < 1.0) {
                continue;
            }
            double best = 0.0; /* largest feasible share s of tau[y] on the grid */
            for (uint32_t g = 1; g <= GRID; ++g) {
                const double sh = (double)g / GRID;
                hf_real_t tq[3] = {HF_R(0.0), HF_R(0.0), HF_R(0.0)};
                for (uint32_t q = 0; q < p; ++q) {
                    tq[prio[q]] = out.tau_achieved[prio[q]];
                }
                tq[y] = (hf_real_t)(sh * (double)tau[y]);
                hf_minpower_step(&ref, tq, ready, &ro);
                if ((ro.flags & HF_MP_FLAG_INFEASIBLE) == 0U) {
                    best = sh;
                }
            }
            const double got = (double)out.tau_achieved[y] / (double)tau[y];
            const double tol = 1.0 / 256.0 + TOL_TAU * TAU_SCALE[y] / fabs((double)tau[y]);
            worst_short = fmax(worst_short, best - got);
            if (got < best - tol) {
                printf("  case %u axis %u: achieved share %.5f, scan finds %.5f feasible\n", k, y,
                       got, best);
                fail();
            }
            ++n_checked;
            if (p == HF_DOF - 1U && got > 1e-3 && best < 1.0) {
                ++n_given_back; /* the last axis, cut, still keeps a share */
            }
        }
    }
    printf("  %u random demands: infeasible %u (budget ran out %u), axes checked %u, lowest axis "
           "cut but kept a share %u; worst shortfall vs scan %.2e of the demand\n",
           N, n_inf, n_budget, n_checked, n_given_back, worst_short);
    assert_true(n_inf > 40 && n_checked > 100 && n_given_back > 5);
    /* Double: the default budget suffices for all of them; float: its slow dual solves run
     * out of budget on about one in ten (those are skipped above, the limits still kept). */
    assert_true(n_budget <= (HF_REAL_IS_FLOAT ? n_inf / 5U : 0U));
}

/* The work budget (hf_minpower_config_t.work_budget) bounds a step; what it gives up, measured
 * on the random-demand set of test_minpower__random_demands_never_exceed_limits (the same
 * generator and seed: 12000 demands up to about 1.7x the capacity, a random mask in one call out
 * of four) against the unbounded step (work_budget 0), for the default budget and, printed only,
 * a few others:
 *  - met: demands the unbounded step meets that the bounded one does not (a false INFEASIBLE);
 *  - tau loss: max over the axes of |tau_achieved(bounded) - tau_achieved(unbounded)| /
 *    TAU_SCALE, i.e. how much of the demand the bound gives up (or, rarely, gains);
 *  - cost: (cost_bounded - cost_unbounded) / cost_unbounded where both meet tau.
 * Every bounded result keeps the limits. The asserted bounds are those docs/alloc.md states. */
static void test_minpower__work_budget_bounds_the_step_at_a_small_quality_loss(void **state)
{
    (void)state;
    hf_vessel_t v;
    static hf_minpower_t unb;
    static hf_minpower_t bnd;
    hf_minpower_output_t ou;
    hf_minpower_output_t ob;
    tanker(&v);
    hf_minpower_config_t cu;
    hf_minpower_config_default(&cu);
    cu.work_budget = 0U;
    assert_int_equal(hf_minpower_init(&unb, &v, &cu), HF_OK);
    static const uint32_t budgets[] = {HF_MP_WORK_BUDGET, 250U, 800U, 1000U, 1500U, 3000U};
    printf("  budget  ran out  lost met  tau loss max / mean  loss > 5%%  cost rel diff max  work "
           "max\n");
    uint32_t max_work_unb = 0;
    uint32_t d_work = 0, d_lost = 0, d_big = 0; /* the default budget's figures */
    double d_loss = 0.0, d_mean = 0.0, d_cost = 0.0;
    for (size_t b = 0; b < sizeof budgets / sizeof budgets[0]; ++b) {
        hf_minpower_config_t cb = cu;
        cb.work_budget = budgets[b];
        assert_int_equal(hf_minpower_init(&bnd, &v, &cb), HF_OK);
        uint64_t s = 0x9E3779B97F4A7C15ULL; /* the seed of rng_state: the same demand set */
        uint32_t n_hit = 0, lost = 0, max_work = 0, n_big = 0;
        double tau_loss = 0.0, tau_loss_sum = 0.0, cost_diff = 0.0;
        const uint32_t N = 12000;
        for (uint32_t k = 0; k < N; ++k) {
            const double u0 = urand_from(&s), u1 = urand_from(&s), u2 = urand_from(&s);
            const hf_real_t tau[3] = {(hf_real_t)((2.0 * u0 - 1.0) * 2.6e6),
                                      (hf_real_t)((2.0 * u1 - 1.0) * 1.8e6),
                                      (hf_real_t)((2.0 * u2 - 1.0) * 2.4e8)};
            hf_mask_t ready = 0x3FU;
            if ((k & 3U) == 3U) {
                ready = (hf_mask_t)(urand_from(&s) * 64.0) & 0x3FU;
            }
            hf_minpower_step(&unb, tau, ready, &ou);
            hf_minpower_step(&bnd, tau, ready, &ob);
            char why[128] = "";
            assert_true(limits_ok(&v, &bnd.T, ob.f, ready, why, sizeof why));
            n_hit += (ob.flags & HF_MP_FLAG_BUDGET) != 0U;
            max_work = ob.work > max_work ? ob.work : max_work;
            max_work_unb = ou.work > max_work_unb ? ou.work : max_work_unb;
            const bool met_u = (ou.flags & HF_MP_FLAG_INFEASIBLE) == 0U;
            const bool met_b = (ob.flags & HF_MP_FLAG_INFEASIBLE) == 0U;
            lost += met_u && !met_b;
            double e = 0.0;
            for (uint32_t r = 0; r < 3; ++r) {
                e = fmax(e, fabs((double)ob.tau_achieved[r] - (double)ou.tau_achieved[r]) /
                                TAU_SCALE[r]);
            }
            n_big += e > 0.05;
            tau_loss = fmax(tau_loss, e);
            tau_loss_sum += e;
            if (met_u && met_b) {
                cost_diff = fmax(cost_diff, ((double)ob.cost - (double)ou.cost) /
                                                fmax((double)ou.cost, 1e-12));
            }
        }
        printf("  %6u  %7u  %8u  %8.2e / %8.2e  %9u  %17.2e  %8u\n", budgets[b], n_hit, lost,
               tau_loss, tau_loss_sum / N, n_big, cost_diff, max_work);
        if (b == 0) {
            d_work = max_work;
            d_lost = lost;
            d_loss = tau_loss;
            d_mean = tau_loss_sum / N;
            d_cost = cost_diff;
            d_big = n_big;
        }
    }
    printf("  unbounded: work max %u\n", max_work_unb);
    assert_true(d_work <= HF_MP_WORK_BUDGET);
    assert_true(d_lost == 0U);
    /* Double: no demand loses more than 5 % of TAU_SCALE, mean <= 1e-3. Float: its dual solves
     * converge slowly (the unbounded float step needs up to ~17k work units, most of it in the
     * failing passes of the give-back of infeasible demands), so at the default budget the
     * give-back is often cut short: about 4 % of the demands lose more than 5 % (a yielded
     * axis not given back in full), mean 1.6e-2. Known weakness, bounded here at the measured
     * figures with a margin; see docs/alloc.md. */
    assert_true(d_loss <= (HF_REAL_IS_FLOAT ? 1.5 : 0.05));
    assert_true(d_big <= (HF_REAL_IS_FLOAT ? 600U : 0U));
    assert_true(d_mean <= (HF_REAL_IS_FLOAT ? 2e-2 : 1e-3));
    assert_true(d_cost <= 1e-6);
}

/* ---- failures, bad input, under-actuation ----------------------------------------------- */

static void test_minpower__failed_thruster_and_power_group_excluded_in_same_call(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_minpower_t mp;
    hf_minpower_output_t out;
    tanker(&v);
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_OK);
    const hf_real_t tau[3] = {HF_R(2.0e5), HF_R(1.0e5), HF_R(-1.2e7)};
    hf_minpower_step(&mp, tau, 0x3FU, &out);
    assert_true(out.f[0] != HF_R(0.0) && out.f[1] != HF_R(0.0) && out.f[3] != HF_R(0.0));
    /* No.2 failed and power group 1 (No.1 + No.3) lost: the very next call excludes them. */
    const hf_mask_t ready = 0x3FU & ~(hf_mask_t)0x2U & ~hf_vessel_group_mask(&v, 1);
    hf_minpower_step(&mp, tau, ready, &out);
    assert_true(out.f[0] == HF_R(0.0));
    assert_true(out.f[1] == HF_R(0.0));
    assert_true(out.f[2] == HF_R(0.0) && out.f[3] == HF_R(0.0));
    assert_true((out.flags & HF_MP_FLAG_INFEASIBLE) == 0U);
    assert_true(residual(&mp, out.f, tau) < TOL_TAU);
    /* Back to all ready. */
    hf_minpower_step(&mp, tau, 0x3FU, &out);
    assert_true(out.f[0] != HF_R(0.0) && out.f[3] != HF_R(0.0));
}

static void test_minpower__factors_rebuilt_only_when_mask_or_limits_change(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_minpower_t mp;
    hf_minpower_output_t out;
    tanker(&v);
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_OK);
    const hf_real_t tau[3] = {HF_R(1.0e5), HF_R(1.0e5), HF_R(1.0e6)};
    for (int k = 0; k < 10; ++k) {
        hf_minpower_step(&mp, tau, 0x3FU, &out);
    }
    assert_int_equal(mp.err.refactor, 1);
    hf_minpower_step(&mp, tau, 0x3EU, &out);
    hf_minpower_step(&mp, tau, 0x3EU, &out);
    assert_int_equal(mp.err.refactor, 2);
    /* Derate No.6 to 400 kN: the weights change once, the limit is respected. */
    assert_int_equal(hf_minpower_set_limits(&mp, 5, HF_R(4.0e5), HF_R(2.0e5)), HF_OK);
    const hf_real_t big[3] = {HF_R(9.0e5), HF_R(0.0), HF_R(0.0)};
    hf_minpower_step(&mp, big, 0x3EU, &out);
    hf_minpower_step(&mp, big, 0x3EU, &out);
    assert_int_equal(mp.err.refactor, 3);
    assert_true(hypot((double)out.f[7], (double)out.f[8]) <= 4.0e5 * (1.0 + 1e-6));
    assert_int_equal(hf_minpower_set_limits(&mp, 5, HF_R(-1.0), HF_R(0.0)), HF_E_RANGE);
    assert_int_equal(hf_minpower_set_limits(&mp, 99, HF_R(1.0), HF_R(0.0)), HF_E_ARG);
}

static void test_minpower__nan_demand_gives_zero_thrust_and_flag(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_minpower_t mp;
    hf_minpower_output_t out;
    tanker(&v);
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_OK);
    const hf_real_t bad[4][3] = {{(hf_real_t)NAN, HF_R(0.0), HF_R(0.0)},
                                 {HF_R(0.0), (hf_real_t)INFINITY, HF_R(0.0)},
                                 {HF_R(0.0), HF_R(0.0), -(hf_real_t)INFINITY},
                                 {(hf_real_t)NAN, (hf_real_t)NAN, (hf_real_t)NAN}};
    for (int k = 0; k < 4; ++k) {
        hf_minpower_step(&mp, bad[k], 0x3FU, &out);
        assert_true((out.flags & HF_MP_FLAG_BAD_INPUT) != 0U);
        for (uint32_t j = 0; j < HF_MAX_GEN; ++j) {
            assert_true(out.f[j] == HF_R(0.0));
        }
        assert_true(out.cost == HF_R(0.0));
    }
    assert_int_equal(mp.err.bad_input, 4);
    hf_minpower_step(&mp, NULL, 0x3FU, &out);
    assert_true((out.flags & HF_MP_FLAG_BAD_INPUT) != 0U);
    /* No thruster ready at all. */
    const hf_real_t tau[3] = {HF_R(1.0e5), HF_R(0.0), HF_R(0.0)};
    hf_minpower_step(&mp, tau, 0U, &out);
    assert_true((out.flags & HF_MP_FLAG_NO_THRUSTER) != 0U);
    assert_true((out.flags & HF_MP_FLAG_INFEASIBLE) != 0U);
    for (uint32_t j = 0; j < HF_MAX_GEN; ++j) {
        assert_true(out.f[j] == HF_R(0.0));
    }
}

/* Saturated demands (closed form beyond a thrust limit, feasible): the step reaches the
 * independent SLSQP optimum (discs, rudder cone, bounds) to 1e-6 relative cost in double (the
 * active-set heuristic alone was up to 6e-4 above it: an azimuth clamped at a fixed direction
 * instead of sliding along its circle), meets tau, keeps every limit and flags SATURATED. The
 * general path (active set + exact polish) reaches the same optimum. */
static void test_minpower__saturated_demands_reach_the_slsqp_optimum(void **state)
{
    (void)state;
    hf_vessel_t v;
    static hf_minpower_t mp;
    static hf_minpower_t gen;
    hf_minpower_output_t out;
    hf_minpower_output_t og;
    tanker(&v);
    hf_minpower_config_t cfg;
    hf_minpower_config_default(&cfg);
    assert_int_equal(hf_minpower_init(&mp, &v, &cfg), HF_OK);
    cfg.general_only = true;
    assert_int_equal(hf_minpower_init(&gen, &v, &cfg), HF_OK);
    const double tol = HF_REAL_IS_FLOAT ? 1e-4 : 1e-6;
    double worst = 0.0;
    double worst_gen = 0.0;
    for (uint32_t k = 0; k < MPREF_NSAT; ++k) {
        hf_real_t tau[3];
        set_tau(tau, mpref_sat_tau[k]);
        hf_minpower_step(&mp, tau, 0x3FU, &out);
        hf_minpower_step(&gen, tau, 0x3FU, &og);
        char why[96] = "";
        assert_true(limits_ok(&v, &mp.T, out.f, 0x3FU, why, sizeof why));
        assert_true(limits_ok(&v, &gen.T, og.f, 0x3FU, why, sizeof why));
        assert_true(residual(&mp, out.f, tau) < TOL_TAU);
        assert_true(residual(&gen, og.f, tau) < TOL_TAU);
        assert_true((out.flags & HF_MP_FLAG_SATURATED) != 0U);
        assert_true((out.flags & HF_MP_FLAG_INFEASIBLE) == 0U);
        assert_true((og.flags & HF_MP_FLAG_SATURATED) != 0U);
        const double ref = mpref_sat_opt_cost[k];
        /* cost recomputed here from f, not taken from out.cost */
        double c = 0.0;
        double cg = 0.0;
        for (uint32_t j = 0; j < mp.T.m; ++j) {
            const double q = (double)out.f[j] / (double)v.thr[mp.T.col_thr[j]].max_fwd_N;
            const double qg = (double)og.f[j] / (double)v.thr[mp.T.col_thr[j]].max_fwd_N;
            c += q * q;
            cg += qg * qg;
        }
        assert_true(fabs(c - (double)out.cost) <= 1e-5 * c);
        worst = fmax(worst, fabs(c - ref) / ref);
        worst_gen = fmax(worst_gen, fabs(cg - ref) / ref);
    }
    printf("  %d saturated demands: max |cost - SLSQP| / SLSQP = %.2e (general path %.2e)\n",
           MPREF_NSAT, worst, worst_gen);
    assert_true(worst <= tol);
    assert_true(worst_gen <= tol);
}

/* max_j |a_j - b_j| (a plain loop: aarch64 gcc 12 -O3 vectorising an fmax reduction over
 * float inputs in the caller hit an internal compiler error). */
static double max_abs_diff(const hf_real_t *a, const hf_real_t *b, uint32_t m)
{
    double e = 0.0;
    for (uint32_t j = 0; j < m; ++j) {
        const double d = fabs((double)a[j] - (double)b[j]);
        if (d > e) {
            e = d;
        }
    }
    return e;
}

/* The fast paths (closed form with no active limit; rank-one rudder update) give the general
 * active-set path's answer: the same f to 1e-12 of the rating (float: 1e-5), the same flags, on
 * the unconstrained KKT demands and on the rudder-limited ones. */
static void test_minpower__fast_path_equals_general_path(void **state)
{
    (void)state;
    hf_vessel_t v;
    static hf_minpower_t fast;
    static hf_minpower_t gen;
    hf_minpower_output_t of;
    hf_minpower_output_t og;
    tanker(&v);
    hf_minpower_config_t cfg;
    hf_minpower_config_default(&cfg);
    assert_int_equal(hf_minpower_init(&fast, &v, &cfg), HF_OK);
    cfg.general_only = true;
    assert_int_equal(hf_minpower_init(&gen, &v, &cfg), HF_OK);
    const double tol = HF_REAL_IS_FLOAT ? 1e-5 : 1e-12;
    double worst_free = 0.0;
    double worst_rud = 0.0;
    uint32_t n_free = 0;
    uint32_t n_rud = 0;
    for (uint32_t set = 0; set < 3; ++set) {
        const uint32_t n = set == 2 ? MPREF_NRUD : MPREF_NKKT;
        for (uint32_t k = 0; k < n; ++k) {
            hf_real_t tau[3];
            if (set == 2) {
                set_tau(tau, mpref_rud_tau[k]);
            } else {
                if (!(set == 0 ? mpref_tk_inside[k] : mpref_sm_inside[k])) {
                    continue;
                }
                set_tau(tau, set == 0 ? mpref_tk_tau[k] : mpref_sm_tau[k]);
            }
            hf_minpower_step(&fast, tau, 0x3FU, &of);
            hf_minpower_step(&gen, tau, 0x3FU, &og);
            assert_int_equal(of.flags, og.flags);
            assert_int_equal(of.m, og.m);
            double e = max_abs_diff(of.f, og.f, of.m) / 1.5e6;
            for (uint32_t r = 0; r < 3; ++r) {
                e = fmax(e, fabs((double)of.tau_achieved[r] - (double)og.tau_achieved[r]) /
                                TAU_SCALE[r]);
            }
            e = fmax(e, fabs((double)of.cost - (double)og.cost) / fmax((double)og.cost, 1e-3));
            if (set == 2) {
                assert_true((of.flags & HF_MP_FLAG_RUDDER_LIMIT) != 0U);
                worst_rud = fmax(worst_rud, e);
                ++n_rud;
            } else {
                assert_int_equal(of.flags, 0);
                worst_free = fmax(worst_free, e);
                ++n_free;
            }
        }
    }
    printf("  fast vs general path: %u free demands max diff %.1e, %u rudder-limited %.1e\n",
           n_free, worst_free, n_rud, worst_rud);
    assert_true(n_free >= 20 && n_rud == MPREF_NRUD);
    assert_true(worst_free <= tol);
    assert_true(worst_rud <= tol);
}

/* Random demands and masks: the fast paths never give a worse answer than the general path.
 * Whenever both meet tau, the fast cost is at most the general one (+1e-8 relative in double,
 * 1e-4 in float), and in double they agree to that (both are the optimum of the same convex
 * piece); the fast result keeps every limit, and a demand the general path meets is met by
 * the default path too. */
static void test_minpower__fast_path_agrees_with_general_path_on_random_demands(void **state)
{
    (void)state;
    hf_vessel_t v;
    static hf_minpower_t fast;
    static hf_minpower_t gen;
    hf_minpower_output_t of;
    hf_minpower_output_t og;
    tanker(&v);
    hf_minpower_config_t cfg;
    hf_minpower_config_default(&cfg);
    assert_int_equal(hf_minpower_init(&fast, &v, &cfg), HF_OK);
    cfg.general_only = true;
    assert_int_equal(hf_minpower_init(&gen, &v, &cfg), HF_OK);
    const double tol = HF_REAL_IS_FLOAT ? 1e-4 : 1e-8;
    double worst = 0.0;
    uint32_t n_both = 0;
    uint32_t n_gen_worse = 0;
    for (uint32_t k = 0; k < 4000; ++k) {
        const double sc = (k & 1U) != 0U ? 1.0 : 0.5;
        const hf_real_t tau[3] = {(hf_real_t)((2.0 * urand() - 1.0) * 2.0e6 * sc),
                                  (hf_real_t)((2.0 * urand() - 1.0) * 1.2e6 * sc),
                                  (hf_real_t)((2.0 * urand() - 1.0) * 1.6e8 * sc)};
        hf_mask_t ready = 0x3FU;
        if ((k & 7U) == 7U) {
            ready = (hf_mask_t)(urand() * 64.0) & 0x3FU;
        }
        hf_minpower_step(&fast, tau, ready, &of);
        hf_minpower_step(&gen, tau, ready, &og);
        char why[128] = "";
        if (!limits_ok(&v, &fast.T, of.f, ready, why, sizeof why)) {
            printf("  case %u mask 0x%x: %s\n", k, ready, why);
            fail();
        }
        const bool met_f = (of.flags & HF_MP_FLAG_INFEASIBLE) == 0U;
        const bool met_g = (og.flags & HF_MP_FLAG_INFEASIBLE) == 0U;
        if (met_g) {
            assert_true(met_f);
        }
        if (met_f && met_g) {
            assert_true(residual(&fast, of.f, tau) < TOL_TAU);
            /* fast minus general: > 0 would mean the fast path is worse */
            const double d = ((double)of.cost - (double)og.cost) / fmax((double)og.cost, 1e-3);
            if (fabs(d) > tol) {
                printf("  case %u mask 0x%x tau %.17g %.17g %.17g: cost fast %.9g general %.9g "
                       "(flags %x %x, it %u %u)\n",
                       k, ready, (double)tau[0], (double)tau[1], (double)tau[2], (double)of.cost,
                       (double)og.cost, of.flags, og.flags, of.iterations, og.iterations);
            }
            worst = d > worst ? d : worst;
            if (-d > tol) {
                ++n_gen_worse;
            }
            ++n_both;
        }
    }
    printf("  4000 random demands: %u met by both paths, fast path worse by at most %.1e, "
           "general path worse by > %.0e in %u\n",
           n_both, worst, tol, n_gen_worse);
    assert_true(n_both > 1000);
    assert_true(worst <= tol);
    /* The general path's Newton polish reaches the same optimum except, in float, where its
     * warm start can stall above the tolerance (then the active-set result is kept). */
    assert_true(n_gen_worse <= (HF_REAL_IS_FLOAT ? 4U : 0U));
}

/* An absurd demand (1e12 N, far beyond any capacity) must give the same saturated answer as a
 * merely too-large one: the yielding axis is searched relative to the capacity, not to the
 * demand (a bisection on [0, 1e12] at 2^-12 resolution would otherwise return zero thrust). */
static void test_minpower__absurd_demand_gives_capacity_not_zero(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_minpower_t mp;
    hf_minpower_output_t big;
    hf_minpower_output_t huge;
    tanker(&v);
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_OK);
    for (uint32_t a = 0; a < HF_DOF; ++a) {
        hf_real_t t_big[HF_DOF] = {HF_R(0.0), HF_R(0.0), HF_R(0.0)};
        hf_real_t t_huge[HF_DOF] = {HF_R(0.0), HF_R(0.0), HF_R(0.0)};
        t_big[a] = a == 2U ? HF_R(1.0e9) : HF_R(1.0e7); /* ~5x the capacity of the axis */
        t_huge[a] = a == 2U ? HF_R(1.0e15) : HF_R(1.0e12);
        hf_minpower_step(&mp, t_big, 0x3FU, &big);
        hf_minpower_step(&mp, t_huge, 0x3FU, &huge);
        assert_true((huge.flags & HF_MP_FLAG_INFEASIBLE) != 0U);
        assert_true(big.tau_achieved[a] > HF_R(0.0));
        /* within 1 % of each other (both are the axis capacity to 2^-12 of the bound) */
        assert_true(hf_fabs(huge.tau_achieved[a] - big.tau_achieved[a]) <=
                    HF_R(0.01) * big.tau_achieved[a]);
    }
}

static void test_minpower__underactuated_tunnels_only_keep_yaw_and_sway(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_minpower_t mp;
    hf_minpower_output_t out;
    tanker(&v);
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_OK);
    /* Tunnels No.1, No.2, No.5 only: no surge authority (rank 2). */
    const hf_mask_t ready = 0x1U | 0x2U | 0x10U;
    const hf_real_t tau[3] = {HF_R(3.0e5), HF_R(2.0e5), HF_R(2.0e7)};
    hf_minpower_step(&mp, tau, ready, &out);
    assert_true((out.flags & HF_MP_FLAG_UNDERACTUATED) != 0U);
    assert_true((out.flags & HF_MP_FLAG_INFEASIBLE) != 0U);
    assert_true(fabs((double)(out.tau_achieved[1] - tau[1])) / TAU_SCALE[1] < TOL_TAU);
    assert_true(fabs((double)(out.tau_achieved[2] - tau[2])) / TAU_SCALE[2] < TOL_TAU);
    assert_true(fabs((double)out.tau_achieved[0]) / TAU_SCALE[0] < TOL_TAU);
    /* Main propeller only: sway follows from yaw, yaw and surge kept (priority yaw first). */
    const hf_real_t tau2[3] = {HF_R(8.0e5), HF_R(1.0e5), HF_R(1.0e7)};
    hf_minpower_step(&mp, tau2, 0x20U, &out);
    assert_true((out.flags & HF_MP_FLAG_UNDERACTUATED) != 0U);
    assert_true(fabs((double)(out.tau_achieved[2] - tau2[2])) / TAU_SCALE[2] < TOL_TAU);
    assert_true(fabs((double)(out.tau_achieved[0] - tau2[0])) / TAU_SCALE[0] < TOL_TAU);
    char why[96];
    assert_true(limits_ok(&v, &mp.T, out.f, 0x20U, why, sizeof why));
}

static void test_minpower__init_rejects_bad_configuration(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_minpower_t mp;
    hf_minpower_config_t c;
    tanker(&v);
    assert_int_equal(hf_minpower_init(NULL, &v, NULL), HF_E_ARG);
    assert_int_equal(hf_minpower_init(&mp, NULL, NULL), HF_E_ARG);
    hf_minpower_config_default(&c);
    c.priority[1] = 2U; /* not a permutation */
    assert_int_equal(hf_minpower_init(&mp, &v, &c), HF_E_ARG);
    v.thr[0].max_fwd_N = HF_R(0.0);
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_E_RANGE);
    tanker(&v);
    v.thr[5].angle_max_rad = HF_R(1.6); /* rudder beyond 90 deg */
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_E_RANGE);
    tanker(&v);
    v.thr[3].max_rev_N = (hf_real_t)NAN;
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_E_RANGE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_linalg__cholesky_solves_spd_system),
        cmocka_unit_test(test_linalg__pinv_of_rank2_matrix_is_moore_penrose),
        cmocka_unit_test(test_minpower__tanker_T_matches_reference),
        cmocka_unit_test(test_minpower__closed_form_equals_full_kkt_tanker),
        cmocka_unit_test(test_minpower__closed_form_equals_full_kkt_fig2),
        cmocka_unit_test(test_minpower__step_equals_kkt_when_no_limit_is_active),
        cmocka_unit_test(test_minpower__power_group_failure_matches_reduced_kkt),
        cmocka_unit_test(test_minpower__rudder_free_variant_is_optimal_and_beats_paper_procedure),
        cmocka_unit_test(test_minpower__astern_thrust_only_along_minus_x),
        cmocka_unit_test(test_minpower__feasible_demands_are_met_and_infeasible_flagged),
        cmocka_unit_test(test_minpower__infeasible_demand_keeps_yaw_then_sway),
        cmocka_unit_test(test_minpower__random_demands_never_exceed_limits),
        cmocka_unit_test(test_minpower__work_budget_bounds_the_step_at_a_small_quality_loss),
        cmocka_unit_test(
            test_minpower__yielded_surge_gets_back_what_is_producible_after_yaw_and_sway),
        cmocka_unit_test(test_minpower__each_yielded_axis_gets_the_largest_feasible_share),
        cmocka_unit_test(test_minpower__failed_thruster_and_power_group_excluded_in_same_call),
        cmocka_unit_test(test_minpower__factors_rebuilt_only_when_mask_or_limits_change),
        cmocka_unit_test(test_minpower__nan_demand_gives_zero_thrust_and_flag),
        cmocka_unit_test(test_minpower__absurd_demand_gives_capacity_not_zero),
        cmocka_unit_test(test_minpower__saturated_demands_reach_the_slsqp_optimum),
        cmocka_unit_test(test_minpower__fast_path_equals_general_path),
        cmocka_unit_test(test_minpower__fast_path_agrees_with_general_path_on_random_demands),
        cmocka_unit_test(test_minpower__underactuated_tunnels_only_keep_yaw_and_sway),
        cmocka_unit_test(test_minpower__init_rejects_bad_configuration),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
