/// @file test_alloc.c
/// The allocation facade (hf_alloc.h): the method choice, the readiness of thrusters (not
/// columns) for both methods, one flag set and status with the same meaning, the mapping to
/// per-thruster commands, and that the facade gives what the method gives when called directly.
/// References: a 3x3 solve in double written here (one failed thruster of the ROV X leaves a
/// unique solution), the minimum-power step called directly, and the flag definitions.
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hf_alloc.h"
#include "hf_test_vessels.h"

static hf_alloc_t g_a;
static hf_alloc_output_t g_out;

static hf_alloc_input_t input(double x, double y, double n, hf_thr_mask_t ready)
{
    hf_alloc_input_t in;
    in.tau[0] = (hf_real_t)x;
    in.tau[1] = (hf_real_t)y;
    in.tau[2] = (hf_real_t)n;
    in.ready = ready;
    in.angle_rad = NULL;
    return in;
}

static hf_status_t init(const hf_vessel_t *v, hf_alloc_method_t m)
{
    hf_alloc_config_t cfg;
    hf_alloc_config_default(&cfg);
    cfg.method = m;
    return hf_alloc_init(&g_a, v, &cfg);
}

/* The ROV with its two vertical thrusters moved to the front: thruster index i + 2 is Walsh
 * column i, so a thruster mask used as a column mask would fail the wrong thruster. */
static hf_vessel_t rov_verticals_first(void)
{
    const hf_vessel_t r = hf_test_rov();
    hf_vessel_t v = r;
    v.thr[0] = r.thr[4];
    v.thr[1] = r.thr[5];
    for (int i = 0; i < 4; ++i) {
        v.thr[2 + i] = r.thr[i];
    }
    return v;
}

static void test_alloc__method_choice_auto_walsh_minpower(void **state)
{
    (void)state;
    const hf_vessel_t rov = hf_test_rov();
    const hf_vessel_t tk = hf_test_tanker();
    assert_int_equal(init(&rov, HF_ALLOC_AUTO), HF_OK);
    assert_int_equal(g_a.method, HF_ALLOC_WALSH);
    assert_int_equal(g_a.walsh_status, HF_OK);
    assert_int_equal(init(&rov, HF_ALLOC_MINPOWER), HF_OK);
    assert_int_equal(g_a.method, HF_ALLOC_MINPOWER);
    assert_int_equal(init(&tk, HF_ALLOC_AUTO), HF_OK);
    assert_int_equal(g_a.method, HF_ALLOC_MINPOWER);
    assert_int_not_equal(g_a.walsh_status, HF_OK);
    assert_int_equal(init(&tk, HF_ALLOC_WALSH), HF_E_NOT_WALSH);
    assert_false(g_a.configured);
    /* A refused init leaves a safe allocator: zero thrust, BAD_INPUT. */
    const hf_alloc_input_t in = input(1e5, 0, 0, 0x3F);
    hf_alloc_step(&g_a, &in, &g_out);
    assert_true(g_out.f[0] == HF_R(0.0) && g_out.thr.cmd[0].thrust_N == HF_R(0.0));
    assert_int_equal(g_out.status, HF_ALLOC_ST_BAD_INPUT);
    assert_int_equal(init(&tk, (hf_alloc_method_t)7), HF_E_ARG);
    assert_int_equal(hf_alloc_init(NULL, &tk, NULL), HF_E_ARG);
    assert_int_equal(hf_alloc_init(&g_a, NULL, NULL), HF_E_ARG);
}

/* Solve the 3x3 system A x = b in double (partial pivoting). */
static void solve3(double a[3][3], double b[3], double x[3])
{
    for (int c = 0; c < 3; ++c) {
        int p = c;
        for (int r = c + 1; r < 3; ++r) {
            if (fabs(a[r][c]) > fabs(a[p][c])) {
                p = r;
            }
        }
        for (int k = 0; k < 3; ++k) {
            const double t = a[c][k];
            a[c][k] = a[p][k];
            a[p][k] = t;
        }
        const double t = b[c];
        b[c] = b[p];
        b[p] = t;
        for (int r = c + 1; r < 3; ++r) {
            const double f = a[r][c] / a[c][c];
            for (int k = c; k < 3; ++k) {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    for (int r = 2; r >= 0; --r) {
        double s = b[r];
        for (int k = r + 1; k < 3; ++k) {
            s -= a[r][k] * x[k];
        }
        x[r] = s / a[r][r];
    }
}

static void test_alloc__walsh_readiness_is_by_thruster_index_not_column(void **state)
{
    (void)state;
    const hf_vessel_t v = rov_verticals_first();
    assert_int_equal(init(&v, HF_ALLOC_WALSH), HF_OK);
    const double tol = HF_REAL_IS_FLOAT ? 1e-3 : 1e-9;
    for (uint32_t out_thr = 2; out_thr < 6; ++out_thr) {
        const hf_thr_mask_t ready = 0x3Fu & ~(1u << out_thr);
        const double tau[3] = {120.0, -80.0, 30.0};
        const hf_alloc_input_t in = input(tau[0], tau[1], tau[2], ready);
        hf_alloc_step(&g_a, &in, &g_out);
        assert_int_equal(g_out.status, HF_ALLOC_ST_OK);
        /* Reference: the three working columns meet tau exactly (a unique solution). */
        const uint32_t failed_col = out_thr - 2u;
        double a[3][3], b[3] = {tau[0], tau[1], tau[2]}, x[3];
        uint32_t cols[3], n = 0;
        for (uint32_t c = 0; c < 4; ++c) {
            if (c != failed_col) {
                cols[n++] = c;
            }
        }
        for (int r = 0; r < 3; ++r) {
            for (int k = 0; k < 3; ++k) {
                a[r][k] = (double)g_a.cm.t[r][cols[k]];
            }
        }
        solve3(a, b, x);
        assert_true(g_out.f[failed_col] == HF_R(0.0));
        assert_true(g_out.thr.cmd[out_thr].thrust_N == HF_R(0.0));
        assert_true(g_out.thr.cmd[out_thr].speed_rps == HF_R(0.0));
        for (int k = 0; k < 3; ++k) {
            assert_true(fabs((double)g_out.f[cols[k]] - x[k]) <= tol * 750.0);
            /* The mapping: a FIXED thruster's thrust is its column's value. */
            assert_true(fabs((double)g_out.thr.cmd[cols[k] + 2u].thrust_N - x[k]) <= tol * 750.0);
        }
        for (int r = 0; r < 3; ++r) {
            assert_true(fabs((double)g_out.tau_achieved[r] - tau[r]) <= tol * 750.0);
        }
    }
    /* A vertical thruster's readiness does not touch the horizontal allocation. */
    hf_alloc_input_t in = input(120.0, -80.0, 30.0, 0x3F);
    hf_alloc_step(&g_a, &in, &g_out);
    hf_real_t f_all[4];
    memcpy(f_all, g_out.f, sizeof f_all);
    in.ready = 0x3Eu;
    hf_alloc_step(&g_a, &in, &g_out);
    assert_memory_equal(f_all, g_out.f, sizeof f_all);
    assert_true(g_out.thr.cmd[0].thrust_N == HF_R(0.0));
    assert_true(g_a.err.ready_changes >= 5u);
}

static void test_alloc__facade_equals_minpower_called_directly(void **state)
{
    (void)state;
    const hf_vessel_t v = hf_test_tanker();
    assert_int_equal(init(&v, HF_ALLOC_AUTO), HF_OK);
    static hf_minpower_t mp;
    hf_minpower_output_t mo;
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_OK);
    uint64_t s = 0x0123456789ABCDEFull;
    for (uint32_t k = 0; k < 2000; ++k) {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        const double u0 = (double)((s >> 11) & 0xFFFFF) / 1048575.0;
        const double u1 = (double)((s >> 31) & 0xFFFFF) / 1048575.0;
        const double u2 = (double)((s >> 43) & 0xFFFFF) / 1048575.0;
        const hf_thr_mask_t ready = (k % 5u == 4u) ? (hf_thr_mask_t)(s & 0x3Fu) : 0x3Fu;
        const hf_alloc_input_t in =
            input((2 * u0 - 1) * 2.6e6, (2 * u1 - 1) * 1.8e6, (2 * u2 - 1) * 2.4e8, ready);
        hf_alloc_step(&g_a, &in, &g_out);
        hf_minpower_step(&mp, in.tau, ready, &mo);
        assert_int_equal(g_out.flags, mo.flags);
        assert_memory_equal(g_out.f, mo.f, mo.m * sizeof mo.f[0]);
        assert_memory_equal(g_out.tau_achieved, mo.tau_achieved, sizeof mo.tau_achieved);
        assert_int_equal(g_out.status, hf_alloc_status_of(mo.flags));
        for (uint32_t i = 0; i < v.n_thrusters; ++i) {
            if (((ready >> i) & 1u) == 0u) {
                assert_true(g_out.thr.cmd[i].thrust_N == HF_R(0.0));
                assert_true(g_out.thr.cmd[i].speed_rps == HF_R(0.0));
            }
        }
    }
}

static void test_alloc__flags_mean_the_same_for_both_methods(void **state)
{
    (void)state;
    const hf_vessel_t rov = hf_test_rov();
    const hf_vessel_t tk = hf_test_tanker();
    /* Saturation: Walsh clamps (SATURATED, never INFEASIBLE); minimum power proves the huge
     * demand infeasible. */
    assert_int_equal(init(&rov, HF_ALLOC_WALSH), HF_OK);
    hf_alloc_input_t in = input(1e5, -1e5, 1e4, 0x3F);
    hf_alloc_step(&g_a, &in, &g_out);
    assert_int_equal(g_out.flags, HF_ALLOC_FLAG_SATURATED);
    assert_int_equal(g_out.status, HF_ALLOC_ST_SATURATED);
    assert_int_equal(init(&rov, HF_ALLOC_MINPOWER), HF_OK);
    hf_alloc_step(&g_a, &in, &g_out);
    assert_true((g_out.flags & HF_ALLOC_FLAG_INFEASIBLE) != 0u);
    assert_int_equal(g_out.status, HF_ALLOC_ST_INFEASIBLE);
    const hf_vessel_t *vs[2] = {&rov, &tk};
    for (int m = 0; m < 2; ++m) {
        assert_int_equal(init(vs[m], HF_ALLOC_AUTO), HF_OK);
        /* NaN: zero thrust, BAD_INPUT. */
        in = input(NAN, 0, 0, 0x3F);
        hf_alloc_step(&g_a, &in, &g_out);
        assert_int_equal(g_out.flags, HF_ALLOC_FLAG_BAD_INPUT);
        assert_int_equal(g_out.status, HF_ALLOC_ST_BAD_INPUT);
        for (uint32_t c = 0; c < HF_MAX_GEN; ++c) {
            assert_true(g_out.f[c] == HF_R(0.0));
        }
        /* No ready thruster: zero thrust, NO_THRUSTER, + INFEASIBLE for a non-zero demand. */
        in = input(100, 0, 0, 0);
        hf_alloc_step(&g_a, &in, &g_out);
        assert_int_equal(g_out.flags, HF_ALLOC_FLAG_NO_THRUSTER | HF_ALLOC_FLAG_INFEASIBLE);
        assert_int_equal(g_out.status, HF_ALLOC_ST_NO_THRUSTER);
        in = input(0, 0, 0, 0);
        hf_alloc_step(&g_a, &in, &g_out);
        assert_int_equal(g_out.flags, HF_ALLOC_FLAG_NO_THRUSTER);
        for (uint32_t i = 0; i < HF_MAX_THRUSTERS; ++i) {
            assert_true(g_out.thr.cmd[i].thrust_N == HF_R(0.0));
        }
        /* A small demand: met, no flag. */
        in = input(10, 5, 1, 0x3F);
        hf_alloc_step(&g_a, &in, &g_out);
        assert_int_equal(g_out.flags, 0u);
        assert_int_equal(g_out.status, HF_ALLOC_ST_OK);
    }
    /* Under-actuation: the ROV with two thrusters of the same diagonal out. */
    assert_int_equal(init(&rov, HF_ALLOC_WALSH), HF_OK);
    in = input(100, 50, 20, 0x3Fu & ~0x5u);
    hf_alloc_step(&g_a, &in, &g_out);
    assert_true((g_out.flags & HF_ALLOC_FLAG_UNDERACTUATED) != 0u);
    assert_int_equal(g_out.status, HF_ALLOC_ST_UNDERACTUATED);
}

static void test_alloc__status_precedence_and_names(void **state)
{
    (void)state;
    assert_int_equal(hf_alloc_status_of(0u), HF_ALLOC_ST_OK);
    assert_int_equal(hf_alloc_status_of(HF_ALLOC_FLAG_SATURATED | HF_ALLOC_FLAG_RUDDER_LIMIT),
                     HF_ALLOC_ST_SATURATED);
    assert_int_equal(hf_alloc_status_of(HF_ALLOC_FLAG_SATURATED | HF_ALLOC_FLAG_INFEASIBLE),
                     HF_ALLOC_ST_INFEASIBLE);
    assert_int_equal(hf_alloc_status_of(HF_ALLOC_FLAG_INFEASIBLE | HF_ALLOC_FLAG_UNDERACTUATED),
                     HF_ALLOC_ST_UNDERACTUATED);
    assert_int_equal(hf_alloc_status_of(HF_ALLOC_FLAG_NO_THRUSTER | HF_ALLOC_FLAG_INFEASIBLE),
                     HF_ALLOC_ST_NO_THRUSTER);
    assert_int_equal(hf_alloc_status_of(0xFFu), HF_ALLOC_ST_BAD_INPUT);
    assert_int_equal(hf_alloc_status_of(HF_ALLOC_FLAG_BUDGET), HF_ALLOC_ST_OK);
    assert_string_equal(hf_alloc_status_str(HF_ALLOC_ST_INFEASIBLE), "infeasible");
    assert_string_equal(hf_alloc_status_str((hf_alloc_status_t)42), "?");
    assert_string_equal(hf_alloc_flag_str(0), "saturated");
    assert_string_equal(hf_alloc_flag_str(7), "budget");
    assert_null(hf_alloc_flag_str(HF_ALLOC_FLAG_COUNT));
    /* The facade's bits are the minimum-power bits. */
    assert_int_equal(HF_ALLOC_FLAG_INFEASIBLE, HF_MP_FLAG_INFEASIBLE);
    assert_int_equal(HF_ALLOC_FLAG_BUDGET, HF_MP_FLAG_BUDGET);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_alloc__method_choice_auto_walsh_minpower),
        cmocka_unit_test(test_alloc__walsh_readiness_is_by_thruster_index_not_column),
        cmocka_unit_test(test_alloc__facade_equals_minpower_called_directly),
        cmocka_unit_test(test_alloc__flags_mean_the_same_for_both_methods),
        cmocka_unit_test(test_alloc__status_precedence_and_names),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
