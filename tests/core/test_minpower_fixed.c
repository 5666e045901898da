/// @file test_minpower_fixed.c
/// A stuck azimuth used at its fixed angle (hf_minpower_set_fixed_angle, hf_alloc_set_fixed_angle;
/// docs/minpower.md "A stuck azimuth"): against the independent optimum of
/// tests/ref/gen_minpower_fixed.py (scipy SLSQP with the stuck azimuth as one fixed column; the
/// KKT closed form where no limit is active) on the [DP-tanker] tanker, the attainable force
/// kept (stuck at its angle against removed), the mapping of the stuck thruster's command, the
/// release, and the Walsh side (nothing to fix: an error).
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hf_alloc.h"
#include "hf_minpower.h"
#include "minpower_fixed_ref.h"
#include "minpower_ref.h"

#define M_PI 3.14159265358979323846

#if HF_REAL_IS_FLOAT
#define F_TOL    2e-3 /* of the largest rating (1.5 MN): 3 kN */
#define COST_TOL 2e-3
#define CAP_TOL  5e-3
#else
#define F_TOL    2e-5 /* 30 N: the SLSQP reference's own accuracy */
#define COST_TOL 1e-5
#define CAP_TOL  2e-3
#endif

static hf_vessel_t g_v;
static hf_minpower_t g_mp;
static hf_minpower_output_t g_out;
static hf_alloc_t g_a;
static hf_alloc_output_t g_aout;

static void tanker(hf_vessel_t *v)
{
    memset(v, 0, sizeof(*v));
    v->n_thrusters = MPREF_TANKER_N;
    v->alloc_method = HF_ALLOC_MINPOWER;
    for (uint32_t i = 0; i < MPREF_TANKER_N; ++i) {
        const mpref_thr_t *t = &mpref_tanker[i];
        hf_thruster_cfg_t *c = &v->thr[i];
        c->id = t->id;
        c->type = (hf_thruster_type_t)t->type;
        c->x_m = (hf_real_t)t->x;
        c->y_m = (hf_real_t)t->y;
        c->direction_rad = (hf_real_t)t->dir;
        c->max_fwd_N = (hf_real_t)t->fwd;
        c->max_rev_N = (hf_real_t)t->rev;
        c->k_thrust_N_s2 = (hf_real_t)t->k;
        c->angle_min_rad = (hf_real_t)t->amin;
        c->angle_max_rad = (hf_real_t)t->amax;
        c->angle_rate_rad_s = HF_R(0.1);
        c->speed_rate_rps_s = HF_R(0.1);
        c->power_group = t->group;
    }
}

static int setup(void **state)
{
    (void)state;
    tanker(&g_v);
    return hf_minpower_init(&g_mp, &g_v, NULL) == HF_OK ? 0 : -1;
}

/// Every limit of the tanker with thruster `stuck` on the line of body angle b.
static void assert_limits(const hf_real_t *f, int stuck, double b)
{
    for (uint32_t i = 0; i < MPREF_TANKER_N; ++i) {
        const uint32_t j = g_mp.T0.thr_col[i];
        const double fwd = mpref_tanker[i].fwd, rev = mpref_tanker[i].rev;
        assert_true(isfinite((double)f[j]));
        if (g_mp.T0.thr_ncol[i] == 1U) {
            assert_true((double)f[j] <= fwd * (1 + 1e-6) && (double)f[j] >= -rev * (1 + 1e-6) - 1);
            continue;
        }
        const double fx = (double)f[j], fy = (double)f[j + 1U];
        assert_true(hypot(fx, fy) <= fwd * (1 + 1e-6) + 1);
        if ((int)i == stuck) {
            const double t = fx * cos(b) + fy * sin(b), w = -fx * sin(b) + fy * cos(b);
            assert_true(fabs(w) <= 1e-6 * fwd + 1); /* on its line */
            assert_true(t <= fwd * (1 + 1e-6) + 1 && t >= -rev * (1 + 1e-6) - 1);
        }
    }
}

static void run_cases(bool general_only)
{
    hf_minpower_config_t cfg;
    hf_minpower_config_default(&cfg);
    cfg.general_only = general_only;
    assert_int_equal(hf_minpower_init(&g_mp, &g_v, &cfg), HF_OK);
    double worst_f = 0.0, worst_c = 0.0;
    for (int k = 0; k < MPF_N_CASES; ++k) {
        const mpf_case_t *c = &mpf_cases[k];
        const double b = mpref_tanker[c->idx].dir + c->angle_rad;
        hf_minpower_reset(&g_mp);
        assert_int_equal(hf_minpower_set_fixed_angle(&g_mp, (uint32_t)c->idx, (hf_real_t)b), HF_OK);
        const hf_real_t tau[HF_DOF] = {(hf_real_t)c->tau[0], (hf_real_t)c->tau[1],
                                       (hf_real_t)c->tau[2]};
        hf_minpower_step(&g_mp, tau, 0x3F, &g_out);
        assert_int_equal(g_out.flags & HF_MP_FLAG_INFEASIBLE, 0);
        assert_limits(g_out.f, c->idx, b);
        for (uint32_t j = 0; j < MPREF_TANKER_M; ++j) {
            const double d = fabs((double)g_out.f[j] - c->f[j]) / 1.5e6;
            worst_f = d > worst_f ? d : worst_f;
            if (d > F_TOL) {
                print_message("case %d (thruster %d at %.0f deg) column %u: %.1f N, reference "
                              "%.1f N\n",
                              k, c->idx + 1, c->angle_rad * 180.0 / M_PI, j, (double)g_out.f[j],
                              c->f[j]);
                for (uint32_t q = 0; q < MPREF_TANKER_M; ++q) {
                    print_message("  %u: %.1f / %.1f\n", q, (double)g_out.f[q], c->f[q]);
                }
                print_message("  cost %.9f / %.9f flags %x\n", (double)g_out.cost, c->cost,
                              g_out.flags);
            }
            assert_true(d <= F_TOL);
        }
        const double dc = fabs((double)g_out.cost - c->cost) / (c->cost > 1e-3 ? c->cost : 1e-3);
        worst_c = dc > worst_c ? dc : worst_c;
        assert_true(dc <= COST_TOL);
        for (unsigned r = 0; r < HF_DOF; ++r) {
            const double sc = r == 2 ? 1.5e8 : 1.5e6;
            assert_true(fabs((double)g_out.tau_achieved[r] - c->tau[r]) / sc < 10 * F_TOL);
        }
    }
    print_message("%d stuck-azimuth demands (%s path): largest thrust difference %.2e of 1.5 MN, "
                  "largest relative cost difference %.2e\n",
                  MPF_N_CASES, general_only ? "general" : "fast", worst_f, worst_c);
}

static void test_minpower_fixed__matches_the_scipy_optimum_with_the_fixed_column(void **state)
{
    (void)state;
    run_cases(false);
}

static void test_minpower_fixed__general_path_matches_the_scipy_optimum(void **state)
{
    (void)state;
    run_cases(true);
}

/// Largest s with s (cos th, sin th, 0) producible: bisection on the INFEASIBLE flag.
static double attainable(double th, hf_mask_t ready)
{
    double lo = 0.0, hi = 4e6;
    for (int it = 0; it < 40; ++it) {
        const double s = 0.5 * (lo + hi);
        const hf_real_t tau[HF_DOF] = {(hf_real_t)(s * cos(th)), (hf_real_t)(s * sin(th)),
                                       HF_R(0.0)};
        hf_minpower_step(&g_mp, tau, ready, &g_out);
        if ((g_out.flags & HF_MP_FLAG_INFEASIBLE) != 0U) {
            hi = s;
        } else {
            lo = s;
        }
    }
    return lo;
}

static void test_minpower_fixed__a_stuck_azimuth_keeps_most_of_its_capacity(void **state)
{
    (void)state;
    assert_int_equal(hf_minpower_init(&g_mp, &g_v, NULL), HF_OK);
    double sum[3] = {0, 0, 0}, ref[3] = {0, 0, 0};
    for (int d = 0; d < MPF_N_DIR; ++d) {
        const double th = d * 30.0 * M_PI / 180.0;
        hf_minpower_reset(&g_mp);
        const double h = attainable(th, 0x3F);
        const double r = attainable(th, 0x3F & ~(1U << 3));
        assert_int_equal(hf_minpower_set_fixed_angle(&g_mp, 3, (hf_real_t)(M_PI / 2)), HF_OK);
        const double s = attainable(th, 0x3F);
        const double got[3] = {h, s, r};
        const double want[3] = {mpf_cap_healthy[d], mpf_cap_stuck90[d], mpf_cap_removed[d]};
        for (int k = 0; k < 3; ++k) {
            if (fabs(got[k] - want[k]) > CAP_TOL * want[k] + 1e3) {
                print_message("direction %d deg, case %d: %.0f N, reference %.0f N\n", d * 30, k,
                              got[k], want[k]);
            }
            assert_true(fabs(got[k] - want[k]) <= CAP_TOL * want[k] + 1e3);
            sum[k] += got[k];
            ref[k] += want[k];
        }
        /* at its fixed angle it never gives less than removed, never more than healthy */
        assert_true(s >= r * (1.0 - CAP_TOL) - 1e3 && s <= h * (1.0 + CAP_TOL) + 1e3);
    }
    print_message("attainable force (mean of 12 directions, zero moment): healthy %.0f kN, No.4 "
                  "stuck at 90 deg and used there %.0f kN (%.1f %%), No.4 removed %.0f kN (%.1f "
                  "%%); the scipy reference %.1f %% / %.1f %%\n",
                  sum[0] / MPF_N_DIR / 1e3, sum[1] / MPF_N_DIR / 1e3, 100 * sum[1] / sum[0],
                  sum[2] / MPF_N_DIR / 1e3, 100 * sum[2] / sum[0], 100 * ref[1] / ref[0],
                  100 * ref[2] / ref[0]);
    assert_true(sum[1] / sum[0] > sum[2] / sum[0] + 0.1);
}

static void test_minpower_fixed__released_and_reset_give_the_free_azimuth_back(void **state)
{
    (void)state;
    assert_int_equal(hf_minpower_init(&g_mp, &g_v, NULL), HF_OK);
    const hf_real_t tau[HF_DOF] = {HF_R(3e5), HF_R(-2e5), HF_R(1e7)};
    hf_minpower_output_t free_out;
    hf_minpower_step(&g_mp, tau, 0x3F, &free_out);
    assert_int_equal(hf_minpower_set_fixed_angle(&g_mp, 3, HF_R(1.0)), HF_OK);
    hf_minpower_step(&g_mp, tau, 0x3F, &g_out);
    assert_true(g_out.cost > free_out.cost); /* a restriction costs power */
    assert_int_equal(hf_minpower_release_angle(&g_mp, 3), HF_OK);
    hf_minpower_step(&g_mp, tau, 0x3F, &g_out);
    for (uint32_t j = 0; j < g_out.m; ++j) {
        assert_true(g_out.f[j] == free_out.f[j]);
    }
    assert_int_equal(hf_minpower_set_fixed_angle(&g_mp, 3, HF_R(1.0)), HF_OK);
    hf_minpower_reset(&g_mp);
    hf_minpower_step(&g_mp, tau, 0x3F, &g_out);
    for (uint32_t j = 0; j < g_out.m; ++j) {
        assert_true(g_out.f[j] == free_out.f[j]);
    }
    /* bad input: nothing changes */
    assert_int_equal(hf_minpower_set_fixed_angle(&g_mp, 0, HF_R(0.0)), HF_E_ARG); /* tunnel */
    assert_int_equal(hf_minpower_set_fixed_angle(&g_mp, 5, HF_R(0.0)), HF_E_ARG); /* main */
    assert_int_equal(hf_minpower_set_fixed_angle(&g_mp, 9, HF_R(0.0)), HF_E_ARG);
    assert_int_equal(hf_minpower_set_fixed_angle(&g_mp, 3, (hf_real_t)NAN), HF_E_RANGE);
    assert_int_equal(hf_minpower_set_fixed_angle(NULL, 3, HF_R(0.0)), HF_E_ARG);
    assert_int_equal(hf_minpower_release_angle(&g_mp, 9), HF_E_ARG);
    hf_minpower_step(&g_mp, tau, 0x3F, &g_out);
    for (uint32_t j = 0; j < g_out.m; ++j) {
        assert_true(g_out.f[j] == free_out.f[j]);
    }
}

/// Through hf_alloc: the stuck azimuth is commanded at its angle with the signed thrust of its
/// line (reverse where it pushes backwards), every command within its rating, tau met.
static void test_minpower_fixed__alloc_commands_the_stuck_angle_with_a_signed_thrust(void **state)
{
    (void)state;
    hf_alloc_config_t cfg;
    hf_alloc_config_default(&cfg);
    cfg.method = HF_ALLOC_MINPOWER;
    assert_int_equal(hf_alloc_init(&g_a, &g_v, &cfg), HF_OK);
    const hf_real_t stuck = (hf_real_t)(60.0 * M_PI / 180.0);
    assert_int_equal(hf_alloc_set_fixed_angle(&g_a, 3, stuck), HF_OK);
    assert_int_equal(hf_alloc_fixed_mask(&g_a), 1U << 3);
    uint32_t n_neg = 0, n_pos = 0;
    uint64_t rng = 12345;
    for (int k = 0; k < 2000; ++k) {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        const double u1 = (double)(rng % 10007) / 10007.0 - 0.5;
        const double u2 = (double)((rng >> 20) % 10007) / 10007.0 - 0.5;
        const double u3 = (double)((rng >> 40) % 10007) / 10007.0 - 0.5;
        const hf_alloc_input_t in = {
            {(hf_real_t)(3e6 * u1), (hf_real_t)(2e6 * u2), (hf_real_t)(2e8 * u3)}, 0x3F, NULL};
        hf_alloc_step(&g_a, &in, &g_aout);
        const hf_thr_cmd_t *c = &g_aout.thr.cmd[3];
        assert_true(c->angle_rad == stuck);
        assert_true(isfinite((double)c->thrust_N));
        assert_true(c->thrust_N <= g_v.thr[3].max_fwd_N && c->thrust_N >= -g_v.thr[3].max_rev_N);
        n_neg += c->thrust_N < HF_R(-1e3);
        n_pos += c->thrust_N > HF_R(1e3);
        for (uint32_t i = 0; i < MPREF_TANKER_N; ++i) {
            assert_true(g_aout.thr.cmd[i].thrust_N <= g_v.thr[i].max_fwd_N &&
                        g_aout.thr.cmd[i].thrust_N >= -g_v.thr[i].max_rev_N);
        }
        /* the commands reproduce the allocation (the mapping lost nothing of the stuck one) */
        hf_real_t tau_cmd[HF_DOF];
        hf_thrmap_generalised(&g_a.map, &g_aout.thr, NULL, tau_cmd);
        for (unsigned r = 0; r < HF_DOF; ++r) {
            const double sc = r == 2 ? 1.5e8 : 1.5e6;
            assert_true(fabs((double)(tau_cmd[r] - g_aout.tau_achieved[r])) / sc < 1e-4);
        }
    }
    print_message("No.4 stuck at 60 deg, 2000 random demands: pushed forward %u times, reversed "
                  "%u times, always at 60 deg and within its rating\n",
                  n_pos, n_neg);
    assert_true(n_neg > 100 && n_pos > 100);
    assert_int_equal(hf_alloc_release_angle(&g_a, 3), HF_OK);
    assert_int_equal(hf_alloc_fixed_mask(&g_a), 0U);
    assert_int_equal(hf_alloc_set_fixed_angle(&g_a, 0, HF_R(0.0)), HF_E_ARG);
    assert_int_equal(hf_alloc_set_fixed_angle(&g_a, 3, (hf_real_t)INFINITY), HF_E_RANGE);
    assert_int_equal(hf_alloc_fixed_mask(&g_a), 0U);
}

/// The ROV ([ROV-Walsh]): four fixed thrusters of an X layout, allocated by Walsh. Nothing can
/// be stuck at an angle: the call is refused (HF_E_ARG: not an azimuth) and nothing changes.
static void test_minpower_fixed__walsh_rov_has_no_azimuth_to_fix(void **state)
{
    (void)state;
    hf_vessel_t rov;
    memset(&rov, 0, sizeof rov);
    rov.n_thrusters = 4;
    rov.alloc_method = HF_ALLOC_AUTO;
    const double xs[4] = {0.4, 0.4, -0.4, -0.4}, ys[4] = {0.3, -0.3, 0.3, -0.3};
    const double ds[4] = {-45, 45, 45, -45};
    for (int i = 0; i < 4; ++i) {
        hf_thruster_cfg_t *c = &rov.thr[i];
        c->id = i + 1;
        c->type = HF_THR_FIXED;
        c->x_m = (hf_real_t)xs[i];
        c->y_m = (hf_real_t)ys[i];
        c->direction_rad = (hf_real_t)(ds[i] * M_PI / 180.0);
        c->max_fwd_N = HF_R(500.0);
        c->max_rev_N = HF_R(500.0);
        c->k_thrust_N_s2 = HF_R(1.0);
        c->speed_rate_rps_s = HF_R(1.0);
    }
    assert_int_equal(hf_alloc_init(&g_a, &rov, NULL), HF_OK);
    assert_int_equal(g_a.method, HF_ALLOC_WALSH);
    for (uint32_t i = 0; i < 4; ++i) {
        assert_int_equal(hf_alloc_set_fixed_angle(&g_a, i, HF_R(0.3)), HF_E_ARG);
    }
    assert_int_equal(hf_alloc_fixed_mask(&g_a), 0U);
    /* a tanker forced to Walsh would be refused with HF_E_CONFIG; minimum power is its method */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_minpower_fixed__matches_the_scipy_optimum_with_the_fixed_column,
                               setup),
        cmocka_unit_test_setup(test_minpower_fixed__general_path_matches_the_scipy_optimum, setup),
        cmocka_unit_test_setup(test_minpower_fixed__a_stuck_azimuth_keeps_most_of_its_capacity,
                               setup),
        cmocka_unit_test_setup(test_minpower_fixed__released_and_reset_give_the_free_azimuth_back,
                               setup),
        cmocka_unit_test_setup(
            test_minpower_fixed__alloc_commands_the_stuck_angle_with_a_signed_thrust, setup),
        cmocka_unit_test_setup(test_minpower_fixed__walsh_rov_has_no_azimuth_to_fix, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
