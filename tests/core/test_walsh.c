/// @file test_walsh.c
/// Walsh-matrix thrust allocation ([ROV-Walsh] eq. 13-16): Walsh matrices against an independent
/// sequency sort, allocation against numpy pinv (tests/ref/gen_walsh.py -> walsh_ref.h),
/// failures against pinv of the restricted T, under-actuation against a lexicographic SVD
/// solution, refusal of non-Walsh layouts, limits, bad input, and the Q31 path against a
/// double reference computed here over 100k+ random demands including the overflow edges.
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hf_geometry.h"
#include "hf_math.h"
#include "hf_walsh.h"
#include "walsh_ref.h"

#define PI 3.14159265358979323846

#if HF_REAL_IS_FLOAT
#define TOL_REL 2e-5 /* relative to the size of the result vector */
#else
#define TOL_REL 1e-11
#endif

static hf_walsh_t g_w;
static hf_walsh_config_t g_cfg;

/* ---- helpers ------------------------------------------------------------------------------ */

static uint64_t g_rng = 0x9E3779B97F4A7C15ULL;
static uint64_t xorshift64(void)
{
    g_rng ^= g_rng << 13;
    g_rng ^= g_rng >> 7;
    g_rng ^= g_rng << 17;
    return g_rng;
}
static double urand(double lo, double hi)
{
    return lo + (hi - lo) * ((double)(xorshift64() >> 11) * (1.0 / 9007199254740992.0));
}
static int32_t rand_i32(void)
{
    return (int32_t)(uint32_t)(xorshift64() >> 32);
}

static uint32_t popcount(uint32_t x)
{
    uint32_t c = 0;
    for (; x != 0U; x &= x - 1U) {
        ++c;
    }
    return c;
}

static double vmax_abs(const double *v, uint32_t n)
{
    double m = 0.0;
    for (uint32_t i = 0; i < n; ++i) {
        m = fmax(m, fabs(v[i]));
    }
    return m;
}

/* Config from a reference layout; symmetric limits lim (0 -> 1e9, i.e. none in practice). */
static void cfg_from_ref(hf_walsh_config_t *c, const wref_layout_t *L, double lim)
{
    hf_walsh_config_default(c, L->n, L->d);
    for (uint32_t r = 0; r < L->d; ++r) {
        for (uint32_t i = 0; i < L->n; ++i) {
            c->t[r][i] = (hf_real_t)L->t[r][i];
        }
    }
    for (uint32_t i = 0; i < L->n; ++i) {
        c->max_fwd_N[i] = (hf_real_t)(lim > 0.0 ? lim : 1e9);
        c->max_rev_N[i] = (hf_real_t)(lim > 0.0 ? lim : 1e9);
    }
}

static const wref_layout_t *ref_by_name(const char *name)
{
    for (uint32_t k = 0; k < WREF_N_LAYOUTS; ++k) {
        if (strcmp(wref_layouts[k].name, name) == 0) {
            return &wref_layouts[k];
        }
    }
    fail_msg("no reference layout %s", name);
    return NULL;
}

static void init_ref(const wref_layout_t *L, double lim)
{
    cfg_from_ref(&g_cfg, L, lim);
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_OK);
}

/* |got - want|_inf <= TOL_REL * max(|want|_inf, floor). */
static void assert_vec_near(const hf_real_t *got, const double *want, uint32_t n, double floor,
                            const char *what)
{
    const double tol = TOL_REL * fmax(vmax_abs(want, n), floor);
    for (uint32_t i = 0; i < n; ++i) {
        const double e = fabs((double)got[i] - want[i]);
        if (!(e <= tol)) {
            fail_msg("%s[%u]: got %.12g want %.12g (err %.3g > tol %.3g)", what, i, (double)got[i],
                     want[i], e, tol);
        }
    }
}

/* T f in double from the reference T. */
static void ref_tf(const wref_layout_t *L, const hf_real_t *f, double *tau)
{
    for (uint32_t r = 0; r < L->d; ++r) {
        double acc = 0.0;
        for (uint32_t i = 0; i < L->n; ++i) {
            acc += L->t[r][i] * (double)f[i];
        }
        tau[r] = acc;
    }
}

static void tau_of(const wref_layout_t *L, uint32_t s, hf_real_t *tau)
{
    for (uint32_t r = 0; r < L->d; ++r) {
        tau[r] = (hf_real_t)L->tau[s][r];
    }
}

/* ---- Walsh matrices ----------------------------------------------------------------------- */

static void test_walsh__matrix_is_orthogonal_and_sequency_ordered(void **state)
{
    (void)state;
    static int8_t w[HF_WALSH_MAX_N][HF_WALSH_MAX_N];
    for (uint32_t p = 1; p <= 4; ++p) {
        const uint32_t n = 1U << p;
        assert_int_equal(hf_walsh_matrix(p, w), HF_OK);
        const int8_t *ref = p == 1   ? &wref_w2[0][0]
                            : p == 2 ? &wref_w4[0][0]
                            : p == 3 ? &wref_w8[0][0]
                                     : &wref_w16[0][0];
        for (uint32_t k = 0; k < n; ++k) {
            uint32_t changes = 0;
            for (uint32_t i = 0; i < n; ++i) {
                assert_int_equal(w[k][i], ref[k * n + i]);
                assert_int_equal(hf_walsh_entry(p, k, i), w[k][i]);
                if (i > 0 && w[k][i] != w[k][i - 1]) {
                    ++changes;
                }
            }
            assert_int_equal(changes, k); /* sequency order: row k has k sign changes */
            for (uint32_t l = 0; l < n; ++l) {
                int32_t dot = 0;
                for (uint32_t i = 0; i < n; ++i) {
                    dot += w[k][i] * w[l][i];
                }
                assert_int_equal(dot, k == l ? (int32_t)n : 0); /* W W^T = n I */
            }
        }
    }
    assert_int_equal(hf_walsh_matrix(HF_WALSH_MAX_LOG2N + 1U, w), HF_E_ARG);
    assert_int_equal(hf_walsh_matrix(2, NULL), HF_E_ARG);
}

/* ---- structure detection ------------------------------------------------------------------ */

static void test_walsh__detects_rov_x_rows_signs_and_null_space(void **state)
{
    (void)state;
    init_ref(ref_by_name("rov_x"), 750.0);
    /* Design note: T = diag(c, s, m) [W4 rows 1, 2, 3], m = a s - b c; N = row 0. */
    const double c = cos(PI / 4.0), s = sin(PI / 4.0), m = 0.5 * s - 0.25 * c;
    assert_int_equal(g_w.n, 4);
    assert_int_equal(g_w.d, 3);
    assert_int_equal(g_w.row[0], 1);
    assert_int_equal(g_w.row[1], 2);
    assert_int_equal(g_w.row[2], 3);
    assert_int_equal(g_w.null_row[0], 0);
    assert_true(fabs((double)g_w.q[0] - c) < 1e-6);
    assert_true(fabs((double)g_w.q[1] - s) < 1e-6);
    assert_true(fabs((double)g_w.q[2] - m) < 1e-6);

    /* Negated rows: same Walsh rows, negative q_j. */
    for (uint32_t i = 0; i < 4; ++i) {
        g_cfg.t[0][i] = -g_cfg.t[0][i];
        g_cfg.t[2][i] = -g_cfg.t[2][i];
    }
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_OK);
    assert_int_equal(g_w.row[0], 1);
    assert_int_equal(g_w.row[2], 3);
    assert_true(fabs((double)g_w.q[0] + c) < 1e-6);
    assert_true(fabs((double)g_w.q[2] + m) < 1e-6);

    /* The 6-DOF cube frame: six rows, null space {row 0 (all ones), parity row}. */
    init_ref(ref_by_name("cube6"), 0.0);
    assert_int_equal(g_w.n - g_w.d, 2);
    int8_t w[HF_WALSH_MAX_N][HF_WALSH_MAX_N];
    assert_int_equal(hf_walsh_matrix(3, w), HF_OK);
    /* all-ones row (sequency 0) and the parity row sx sy sz */
    assert_int_equal(g_w.null_row[0], 0);
    const uint32_t kp = g_w.null_row[1];
    for (uint32_t i = 0; i < 8; ++i) {
        const int32_t parity = (popcount(i) & 1U) ? -1 : 1;
        assert_int_equal(w[kp][i], parity);
    }
}

static void test_walsh__refuses_non_walsh_layouts(void **state)
{
    (void)state;
    /* Tanker-like 4-column layout: bow and stern tunnels, two main propellers. Zeros in rows. */
    hf_walsh_config_default(&g_cfg, 4, 3);
    const double tank[3][4] = {{0, 0, 1, 1}, {1, 1, 0, 0}, {110, -120, -12, 12}};
    for (uint32_t r = 0; r < 3; ++r) {
        for (uint32_t i = 0; i < 4; ++i) {
            g_cfg.t[r][i] = (hf_real_t)tank[r][i];
            g_cfg.max_fwd_N[i] = g_cfg.max_rev_N[i] = HF_R(1e5);
        }
    }
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_E_NOT_WALSH);
    assert_int_equal(g_w.n, 0); /* safe state */

    /* Perturbed ROV X: thruster 1 at 47 deg instead of 45 -> refused ... */
    const wref_layout_t *L = ref_by_name("rov_x");
    cfg_from_ref(&g_cfg, L, 750.0);
    const double a = 47.0 * PI / 180.0;
    g_cfg.t[0][0] = (hf_real_t)cos(a);
    g_cfg.t[1][0] = (hf_real_t)sin(a);
    g_cfg.t[2][0] = (hf_real_t)(0.5 * sin(a) - 0.25 * cos(a));
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_E_NOT_WALSH);
    /* ... a perturbation at a tenth of the tolerance is accepted, beyond twice it refused. */
    cfg_from_ref(&g_cfg, L, 750.0);
    g_cfg.t[1][2] = (hf_real_t)(L->t[1][2] * (1.0 + 0.1 * (double)HF_WALSH_DEFAULT_TOL));
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_OK);
    g_cfg.t[1][2] = (hf_real_t)(L->t[1][2] * (1.0 + 2.0 * (double)HF_WALSH_DEFAULT_TOL));
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_E_NOT_WALSH);

    /* Non-power-of-two n (the tanker's 6 columns, 3 columns). */
    cfg_from_ref(&g_cfg, L, 750.0);
    g_cfg.n = 6;
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_E_NOT_WALSH);
    g_cfg.n = 3;
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_E_NOT_WALSH);
    /* A zero row, a repeated Walsh row (rank 2), sizes. */
    cfg_from_ref(&g_cfg, L, 750.0);
    for (uint32_t i = 0; i < 4; ++i) {
        g_cfg.t[2][i] = HF_R(0.0);
    }
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_E_NOT_WALSH);
    for (uint32_t i = 0; i < 4; ++i) {
        g_cfg.t[2][i] = HF_R(3.0) * g_cfg.t[0][i];
    }
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_E_SINGULAR);
    cfg_from_ref(&g_cfg, L, 750.0);
    g_cfg.n = 32;
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_E_CAPACITY);
    g_cfg.n = 4;
    g_cfg.d = 5;
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_E_ARG);
    g_cfg.d = 0;
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_E_ARG);
    g_cfg.d = 3;
    g_cfg.t[1][1] = (hf_real_t)NAN;
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_E_ARG);
    cfg_from_ref(&g_cfg, L, 750.0);
    g_cfg.max_fwd_N[2] = HF_R(0.0);
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_E_RANGE);
    g_cfg.max_fwd_N[2] = (hf_real_t)NAN;
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_E_RANGE);
    cfg_from_ref(&g_cfg, L, 750.0);
    g_cfg.priority[1] = g_cfg.priority[0];
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_E_ARG);
    cfg_from_ref(&g_cfg, L, 750.0);
    g_cfg.rel_tol = HF_R(0.0);
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_E_ARG);
    assert_int_equal(hf_walsh_init(NULL, &g_cfg), HF_E_ARG);
    assert_int_equal(hf_walsh_init(&g_w, NULL), HF_E_ARG);
    /* An allocator whose init failed commands zero thrust and refuses failure sets. */
    hf_walsh_output_t out;
    const hf_real_t tau[3] = {HF_R(1.0), HF_R(2.0), HF_R(3.0)};
    hf_walsh_step(&g_w, tau, &out);
    assert_int_equal(out.status, HF_E_ARG);
    assert_true(out.f_N[0] == HF_R(0.0));
    assert_int_equal(hf_walsh_set_failed(&g_w, 1U), HF_E_ARG);
}

/* ---- all thrusters (eq. 13) --------------------------------------------------------------- */

static void test_walsh__nominal_equals_numpy_pinv(void **state)
{
    (void)state;
    for (uint32_t k = 0; k < WREF_N_LAYOUTS; ++k) {
        const wref_layout_t *L = &wref_layouts[k];
        init_ref(L, 0.0);
        for (uint32_t s = 0; s < WREF_NTAU; ++s) {
            hf_real_t tau[HF_WALSH_MAX_D], f[HF_WALSH_MAX_N], f2[HF_WALSH_MAX_N];
            tau_of(L, s, tau);
            hf_walsh_alloc_nominal(&g_w, tau, f);
            assert_vec_near(f, L->f[s], L->n, 0.0, L->name);
            hf_walsh_alloc(&g_w, tau, f2);
            assert_vec_near(f2, L->f[s], L->n, 0.0, L->name);
            double tf[HF_WALSH_MAX_D];
            ref_tf(L, f, tf); /* T f = tau */
            for (uint32_t r = 0; r < L->d; ++r) {
                assert_true(fabs(tf[r] - L->tau[s][r]) <=
                            TOL_REL * 10.0 * vmax_abs(L->tau[s], L->d));
            }
        }
    }
}

/* ---- failures (eq. 14-16) ----------------------------------------------------------------- */

static void test_walsh__every_single_failure_keeps_tau_with_failed_thrust_zero(void **state)
{
    (void)state;
    uint32_t handled = 0, refused = 0;
    for (uint32_t k = 0; k < WREF_N_LAYOUTS; ++k) {
        const wref_layout_t *L = &wref_layouts[k];
        init_ref(L, 0.0);
        for (uint32_t fk = 0; fk < L->n; ++fk) {
            const hf_status_t st = hf_walsh_set_failed(&g_w, (hf_mask_t)1U << fk);
            assert_int_equal(st, L->fail1_ok[fk] ? HF_OK : HF_E_UNDERACTUATED);
            for (uint32_t s = 0; s < WREF_NTAU; ++s) {
                hf_real_t tau[HF_WALSH_MAX_D], f[HF_WALSH_MAX_N];
                tau_of(L, s, tau);
                hf_walsh_alloc(&g_w, tau, f);
                assert_true(f[fk] == HF_R(0.0)); /* exactly */
                for (uint32_t i = 0; i < L->n; ++i) {
                    assert_true(hf_isfinite(f[i]));
                }
                if (L->fail1_ok[fk]) {
                    /* the minimum-norm f with f_k = 0 (numpy pinv of the restricted T) */
                    assert_vec_near(f, L->f_fail1[fk][s], L->n, 0.0, L->name);
                    double tf[HF_WALSH_MAX_D];
                    ref_tf(L, f, tf);
                    for (uint32_t r = 0; r < L->d; ++r) {
                        assert_true(fabs(tf[r] - L->tau[s][r]) <=
                                    TOL_REL * 10.0 * vmax_abs(L->tau[s], L->d));
                    }
                }
            }
            if (L->fail1_ok[fk]) {
                ++handled;
            } else {
                ++refused;
            }
        }
    }
    /* rov_x 4 + rov_x8 8 + cube6 8 + syn16 16 + syn2x1 2 handled; syn4x4 (n = d) 4 refused. */
    assert_int_equal(handled, 38);
    assert_int_equal(refused, 4);
}

static void test_walsh__two_failures_on_8x6_handled_or_refused_as_the_maths_says(void **state)
{
    (void)state;
    const wref_layout_t *L = ref_by_name("cube6");
    init_ref(L, 0.0);
    uint32_t ok_pairs = 0;
    for (uint32_t p = 0; p < WREF_N_PAIRS; ++p) {
        const wref_pair_t *P = &wref_cube_pairs[p];
        const hf_status_t st =
            hf_walsh_set_failed(&g_w, ((hf_mask_t)1U << P->k) | ((hf_mask_t)1U << P->l));
        /* W_N[:, {k,l}] = [[1, 1], [par_k, par_l]] is singular iff the parities are equal,
         * which is exactly when numpy finds rank(T[:, working]) < 6. */
        assert_int_equal(st, P->ok ? HF_OK : HF_E_UNDERACTUATED);
        assert_int_equal(g_w.mode, P->ok ? HF_WALSH_MODE_NULLSPACE : HF_WALSH_MODE_FALLBACK);
        for (uint32_t s = 0; s < WREF_NTAU; ++s) {
            hf_real_t tau[HF_WALSH_MAX_D], f[HF_WALSH_MAX_N];
            tau_of(L, s, tau);
            hf_walsh_alloc(&g_w, tau, f);
            assert_true(f[P->k] == HF_R(0.0) && f[P->l] == HF_R(0.0));
            if (P->ok) {
                assert_vec_near(f, P->f[s], 8, 0.0, "cube pair");
            }
            hf_walsh_output_t out;
            hf_walsh_step(&g_w, tau, &out);
            assert_int_equal(out.status, P->ok ? HF_OK : HF_E_UNDERACTUATED);
        }
        ok_pairs += P->ok ? 1U : 0U;
    }
    assert_int_equal(ok_pairs, 16);
}

static void test_walsh__underactuated_rov_uses_prioritised_least_squares(void **state)
{
    (void)state;
    const wref_layout_t *L = ref_by_name("rov_x");
    init_ref(L, 0.0);
    for (uint32_t c = 0; c < WREF_N_FALLBACK; ++c) {
        const wref_fallback_t *F = &wref_rov_fallback[c];
        assert_int_equal(hf_walsh_set_failed(&g_w, F->failed), HF_E_UNDERACTUATED);
        for (uint32_t s = 0; s < WREF_NTAU; ++s) {
            hf_real_t tau[3], f[4];
            for (uint32_t r = 0; r < 3; ++r) {
                tau[r] = (hf_real_t)wref_fallback_tau[s][r];
            }
            hf_walsh_alloc(&g_w, tau, f);
            assert_vec_near(f, F->f[s], 4, 1.0, "fallback f");
            hf_walsh_output_t out;
            hf_walsh_step(&g_w, tau, &out);
            assert_int_equal(out.status, HF_E_UNDERACTUATED);
            assert_vec_near(out.tau_achieved, F->tau_ach[s], 3, 1.0, "fallback tau");
            for (uint32_t i = 0; i < 4; ++i) {
                if ((F->failed >> i) & 1U) {
                    assert_true(out.f_N[i] == HF_R(0.0));
                }
            }
            /* With two working thrusters yaw (top priority) is always met exactly. */
            if (popcount(F->failed) == 2) {
                assert_true(fabs((double)out.tau_achieved[2] - (double)tau[2]) <=
                            TOL_REL * 10.0 * fabs((double)tau[2]) + 1e-9);
            }
        }
    }
    assert_true(g_w.err.underactuated > 0U);
}

static void test_walsh__fallback_priority_is_configurable(void **state)
{
    (void)state;
    const wref_layout_t *L = ref_by_name("rov_x");
    cfg_from_ref(&g_cfg, L, 0.0);
    assert_int_equal(g_cfg.priority[0], 2); /* default: yaw, sway, surge */
    assert_int_equal(g_cfg.priority[1], 1);
    assert_int_equal(g_cfg.priority[2], 0);
    /* Surge first, then sway: with No.1 and No.2 failed the two aft thrusters give
     * X = -c (f3 + f4) and Y = s (f4 - f3) independently, and yaw follows: N = -(m / s) Y. */
    g_cfg.priority[0] = 0;
    g_cfg.priority[1] = 1;
    g_cfg.priority[2] = 2;
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_OK);
    assert_int_equal(hf_walsh_set_failed(&g_w, 0x3U), HF_E_UNDERACTUATED);
    const double c = cos(PI / 4.0), sn = sin(PI / 4.0), m = 0.5 * sn - 0.25 * c;
    for (uint32_t s = 0; s < WREF_NTAU; ++s) {
        hf_real_t tau[3];
        tau_of(L, s, tau);
        hf_walsh_output_t out;
        hf_walsh_step(&g_w, tau, &out);
        assert_int_equal(out.status, HF_E_UNDERACTUATED);
        const double want[3] = {(double)tau[0], (double)tau[1], -(m / sn) * (double)tau[1]};
        assert_vec_near(out.tau_achieved, want, 3, 1.0, "surge-first fallback");
    }
}

static void test_walsh__too_many_failures_report_underactuated_with_finite_output(void **state)
{
    (void)state;
    /* Random failure sets on every layout: whenever set_failed says HF_OK, T f = tau; else
     * the status says under-actuated; always finite, failed exactly zero, within limits. */
    g_rng = 12345;
    for (uint32_t k = 0; k < WREF_N_LAYOUTS; ++k) {
        const wref_layout_t *L = &wref_layouts[k];
        init_ref(L, L->fmax_N * 4.0);
        for (uint32_t trial = 0; trial < 200; ++trial) {
            const hf_mask_t mask = (hf_mask_t)(xorshift64() & ((1ULL << L->n) - 1U));
            const hf_status_t st = hf_walsh_set_failed(&g_w, mask);
            assert_true(st == HF_OK || st == HF_E_UNDERACTUATED);
            if ((uint32_t)popcount(mask) > L->n - L->d) {
                assert_int_equal(st, HF_E_UNDERACTUATED);
            }
            const uint32_t s = trial % WREF_NTAU;
            hf_real_t tau[HF_WALSH_MAX_D];
            tau_of(L, s, tau);
            hf_walsh_output_t out;
            hf_walsh_step(&g_w, tau, &out);
            assert_int_equal(out.status, st);
            for (uint32_t i = 0; i < L->n; ++i) {
                assert_true(hf_isfinite(out.f_N[i]));
                assert_true(out.f_N[i] <= g_w.max_fwd_N[i] && out.f_N[i] >= -g_w.max_rev_N[i]);
                if ((mask >> i) & 1U) {
                    assert_true(out.f_N[i] == HF_R(0.0));
                }
            }
            if (st == HF_OK && out.saturated == 0U) {
                double tf[HF_WALSH_MAX_D];
                ref_tf(L, out.f_N, tf);
                const double tol = TOL_REL * 10.0 * vmax_abs(L->tau[s], L->d);
                for (uint32_t r = 0; r < L->d; ++r) {
                    assert_true(fabs(tf[r] - L->tau[s][r]) <= tol);
                }
            }
        }
    }
    /* All thrusters failed: zero thrust, under-actuated. */
    init_ref(ref_by_name("rov_x"), 750.0);
    assert_int_equal(hf_walsh_set_failed(&g_w, 0xFU), HF_E_UNDERACTUATED);
    hf_walsh_output_t out;
    const hf_real_t tau[3] = {HF_R(100.0), HF_R(-50.0), HF_R(20.0)};
    hf_walsh_step(&g_w, tau, &out);
    assert_int_equal(out.status, HF_E_UNDERACTUATED);
    for (uint32_t i = 0; i < 4; ++i) {
        assert_true(out.f_N[i] == HF_R(0.0));
    }
}

static void test_walsh__set_failed_rejects_bad_masks_and_reset_restores(void **state)
{
    (void)state;
    init_ref(ref_by_name("rov_x"), 750.0);
    assert_int_equal(hf_walsh_set_failed(&g_w, 0x4U), HF_OK);
    assert_int_equal(hf_walsh_set_failed(&g_w, 0x10U), HF_E_ARG); /* bit >= n */
    assert_int_equal(g_w.failed, 0x4U);                           /* unchanged */
    assert_int_equal(hf_walsh_set_failed(NULL, 0U), HF_E_ARG);
    hf_walsh_reset(&g_w);
    assert_int_equal(g_w.mode, HF_WALSH_MODE_NOMINAL);
    assert_int_equal(g_w.failed, 0U);
    const wref_layout_t *L = ref_by_name("rov_x");
    hf_real_t tau[3], f[4];
    tau_of(L, 0, tau);
    hf_walsh_alloc(&g_w, tau, f);
    assert_vec_near(f, L->f[0], 4, 0.0, "after reset");
}

/* ---- init from the vessel geometry -------------------------------------------------------- */

static void rov_vessel(hf_vessel_t *v)
{
    memset(v, 0, sizeof(*v));
    v->n_thrusters = 6;
    const double pos[4][2] = {{0.5, 0.25}, {0.5, -0.25}, {-0.5, -0.25}, {-0.5, 0.25}};
    const double ang[4] = {45.0, -45.0, -135.0, 135.0};
    /* Vertical thrusters first, so thruster index != column index. */
    for (uint32_t i = 0; i < 2; ++i) {
        v->thr[i].id = (int32_t)(5 + i);
        v->thr[i].type = HF_THR_VERTICAL;
        v->thr[i].max_fwd_N = HF_R(300.0);
        v->thr[i].max_rev_N = HF_R(300.0);
    }
    for (uint32_t i = 0; i < 4; ++i) {
        hf_thruster_cfg_t *t = &v->thr[2 + i];
        t->id = (int32_t)(1 + i);
        t->type = HF_THR_FIXED;
        t->x_m = (hf_real_t)pos[i][0];
        t->y_m = (hf_real_t)pos[i][1];
        t->direction_rad = (hf_real_t)(ang[i] * PI / 180.0);
        t->max_fwd_N = HF_R(750.0);
        t->max_rev_N = HF_R(600.0);
    }
}

static void test_walsh__init_from_cfgmat_rov_matches_reference(void **state)
{
    (void)state;
    static hf_vessel_t v;
    static hf_cfgmat_t cm;
    rov_vessel(&v);
    assert_int_equal(hf_cfgmat_build(&cm, &v), HF_OK);
    assert_int_equal(hf_walsh_init_cfgmat(&g_w, &cm, &v, NULL), HF_OK);
    assert_true(g_w.max_fwd_N[1] == HF_R(750.0) && g_w.max_rev_N[1] == HF_R(600.0));
    const wref_layout_t *L = ref_by_name("rov_x");
    for (uint32_t s = 0; s < WREF_NTAU; ++s) {
        hf_real_t tau[3], f[4];
        tau_of(L, s, tau);
        hf_walsh_alloc(&g_w, tau, f);
        assert_vec_near(f, L->f[s], 4, 0.0, "cfgmat rov");
    }
    /* Thruster id 3 (vessel index 4) failed -> column mask via hf_cfgmat_columns_of. */
    const uint64_t cols = hf_cfgmat_columns_of(&cm, (hf_mask_t)1U << 4);
    assert_int_equal(cols, 0x4U);
    assert_int_equal(hf_walsh_set_failed(&g_w, (hf_mask_t)cols), HF_OK);
    hf_real_t tau[3], f[4];
    tau_of(L, 1, tau);
    hf_walsh_alloc(&g_w, tau, f);
    assert_vec_near(f, L->f_fail1[2][1], 4, 0.0, "cfgmat rov, No.3 failed");

    /* An azimuth makes the layout non-Walsh for this allocator. */
    v.thr[3].type = HF_THR_AZIMUTH;
    assert_int_equal(hf_cfgmat_build(&cm, &v), HF_OK);
    assert_int_equal(hf_walsh_init_cfgmat(&g_w, &cm, &v, NULL), HF_E_NOT_WALSH);
    assert_int_equal(hf_walsh_init_cfgmat(&g_w, NULL, &v, NULL), HF_E_ARG);
    /* Options: priority and sat mode carried over, a bad priority refused. */
    rov_vessel(&v);
    assert_int_equal(hf_cfgmat_build(&cm, &v), HF_OK);
    hf_walsh_config_default(&g_cfg, 4, 3);
    g_cfg.sat_mode = HF_WALSH_SAT_SCALE;
    assert_int_equal(hf_walsh_init_cfgmat(&g_w, &cm, &v, &g_cfg), HF_OK);
    assert_int_equal(g_w.sat_mode, HF_WALSH_SAT_SCALE);
    g_cfg.priority[0] = 7;
    assert_int_equal(hf_walsh_init_cfgmat(&g_w, &cm, &v, &g_cfg), HF_E_ARG);
}

/* ---- limits and bad input ----------------------------------------------------------------- */

static void test_walsh__step_clamps_to_limits_and_reports_achieved_tau(void **state)
{
    (void)state;
    const wref_layout_t *L = ref_by_name("rov_x");
    cfg_from_ref(&g_cfg, L, 750.0);
    g_cfg.max_rev_N[3] = HF_R(200.0); /* asymmetric limit on one thruster */
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_OK);
    g_rng = 777;
    uint32_t n_sat = 0, n_free = 0;
    for (uint32_t trial = 0; trial < 20000; ++trial) {
        hf_real_t tau[3];
        const double cap[3] = {4 * 750 * 0.7071, 4 * 750 * 0.7071, 4 * 750 * 0.17678};
        for (uint32_t r = 0; r < 3; ++r) {
            tau[r] = (hf_real_t)urand(-0.6 * cap[r], 0.6 * cap[r]);
        }
        hf_walsh_output_t out;
        hf_real_t f_raw[4];
        hf_walsh_alloc(&g_w, tau, f_raw);
        hf_walsh_step(&g_w, tau, &out);
        assert_int_equal(out.status, HF_OK);
        hf_mask_t expect = 0;
        for (uint32_t i = 0; i < 4; ++i) {
            assert_true(out.f_N[i] <= g_cfg.max_fwd_N[i] && out.f_N[i] >= -g_cfg.max_rev_N[i]);
            if (f_raw[i] > g_cfg.max_fwd_N[i] || f_raw[i] < -g_cfg.max_rev_N[i]) {
                expect |= (hf_mask_t)1U << i;
                /* clamped onto the limit on the side it exceeded */
                assert_true(out.f_N[i] ==
                            (f_raw[i] > HF_R(0.0) ? g_cfg.max_fwd_N[i] : -g_cfg.max_rev_N[i]));
            } else {
                assert_true(out.f_N[i] == f_raw[i]); /* untouched when within limits */
            }
        }
        assert_int_equal(out.saturated, expect);
        double tf[3];
        ref_tf(L, out.f_N, tf);
        assert_vec_near(out.tau_achieved, tf, 3, 1.0, "achieved = T f_clamped");
        if (expect == 0U) {
            const double want[3] = {(double)tau[0], (double)tau[1], (double)tau[2]};
            assert_vec_near(out.tau_achieved, want, 3, 1.0, "achieved = demand");
            ++n_free;
        } else {
            ++n_sat;
        }
    }
    printf("[step] clamp: %u saturated, %u free of 20000\n", n_sat, n_free);
    assert_true(n_sat > 1000U && n_free > 1000U); /* both branches exercised */
    assert_int_equal(g_w.err.saturated, n_sat);
}

static void test_walsh__scale_mode_keeps_the_direction_of_tau(void **state)
{
    (void)state;
    const wref_layout_t *L = ref_by_name("rov_x8");
    cfg_from_ref(&g_cfg, L, 500.0);
    g_cfg.sat_mode = HF_WALSH_SAT_SCALE;
    assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_OK);
    g_rng = 99;
    for (uint32_t trial = 0; trial < 5000; ++trial) {
        hf_real_t tau[3];
        for (uint32_t r = 0; r < 3; ++r) {
            tau[r] = (hf_real_t)urand(-4000.0, 4000.0) * (r == 2 ? HF_R(0.25) : HF_R(1.0));
        }
        hf_walsh_output_t out;
        hf_walsh_step(&g_w, tau, &out);
        assert_true(out.scale > HF_R(0.0) && out.scale <= HF_R(1.0));
        double fmaxabs = 0.0;
        for (uint32_t i = 0; i < 8; ++i) {
            assert_true(fabs((double)out.f_N[i]) <= 500.0);
            fmaxabs = fmax(fmaxabs, fabs((double)out.f_N[i]));
        }
        const double want[3] = {(double)(out.scale * tau[0]), (double)(out.scale * tau[1]),
                                (double)(out.scale * tau[2])};
        assert_vec_near(out.tau_achieved, want, 3, 1.0, "scaled tau");
        if (out.saturated != 0U) {
            assert_true(out.scale < HF_R(1.0));
            assert_true(fmaxabs >= 500.0 * (1.0 - 1e-5)); /* one thruster sits at its limit */
        } else {
            assert_true(out.scale == HF_R(1.0));
        }
    }
}

static void test_walsh__nonfinite_or_huge_input_gives_zero_thrust(void **state)
{
    (void)state;
    init_ref(ref_by_name("rov_x"), 750.0);
    const hf_real_t bad[4][3] = {
        {(hf_real_t)NAN, HF_R(0.0), HF_R(0.0)},
        {HF_R(0.0), (hf_real_t)INFINITY, HF_R(0.0)},
        {HF_R(0.0), HF_R(0.0), -(hf_real_t)INFINITY},
#if HF_REAL_IS_FLOAT
        {HF_R(3e38), HF_R(-3e38), HF_R(3e38)}
    };
#else
        {1e308, -1e308, 1e308}
    };
#endif
    for (uint32_t k = 0; k < 4; ++k) {
        hf_walsh_output_t out;
        out.f_N[0] = HF_R(123.0);
        hf_walsh_step(&g_w, bad[k], &out);
        assert_int_equal(out.status, HF_E_ARG);
        for (uint32_t i = 0; i < 4; ++i) {
            assert_true(out.f_N[i] == HF_R(0.0));
        }
        for (uint32_t r = 0; r < 3; ++r) {
            assert_true(out.tau_achieved[r] == HF_R(0.0));
        }
    }
    assert_int_equal(g_w.err.bad_input, 4);
    hf_walsh_step(&g_w, NULL, &(hf_walsh_output_t){0});
    hf_walsh_step(&g_w, bad[0], NULL); /* no crash */
}

/* ---- fixed point (Q31) -------------------------------------------------------------------- */

/* Independent double reference of the Q31 allocation: f/f_full = pinv(T) (tau_q cap) / f_full
 * with pinv(T) = T^T diag(1/|t_j|^2) (rows orthogonal) and cap_j = n |q_j| f_full, |q_j| =
 * |t_j| / sqrt(n); failure k (n - d = 1): f = f* - (f*_k / z_k) z with z the projection of e_k
 * on null(T). Result clamped to the Q31 range and expressed in Q31 LSBs. */
static void q31_reference(const wref_layout_t *L, const q31_t *tau_q, int32_t fail_k, double *f_lsb)
{
    const uint32_t n = L->n, d = L->d;
    double f[HF_WALSH_MAX_N], rn2[HF_WALSH_MAX_D];
    for (uint32_t r = 0; r < d; ++r) {
        rn2[r] = 0.0;
        for (uint32_t i = 0; i < n; ++i) {
            rn2[r] += L->t[r][i] * L->t[r][i];
        }
    }
    for (uint32_t i = 0; i < n; ++i) {
        double acc = 0.0;
        for (uint32_t r = 0; r < d; ++r) {
            const double absq = sqrt(rn2[r] / (double)n);
            acc += L->t[r][i] * ((double)tau_q[r] / 2147483648.0) * (double)n * absq / rn2[r];
        }
        f[i] = acc;
    }
    if (fail_k >= 0) {
        const uint32_t k = (uint32_t)fail_k;
        double z[HF_WALSH_MAX_N] = {0.0};
        for (uint32_t i = 0; i < n; ++i) {
            z[i] = i == k ? 1.0 : 0.0;
            for (uint32_t r = 0; r < d; ++r) {
                z[i] -= L->t[r][k] * L->t[r][i] / rn2[r];
            }
        }
        const double lam = f[k] / z[k];
        for (uint32_t i = 0; i < n; ++i) {
            f[i] -= lam * z[i];
        }
    }
    for (uint32_t i = 0; i < n; ++i) {
        f_lsb[i] = fmin(fmax(f[i] * 2147483648.0, -2147483648.0), 2147483647.0);
    }
}

static void q31_demand(uint32_t d, uint32_t trial, q31_t *tau_q)
{
    for (uint32_t r = 0; r < d; ++r) {
        const int32_t x = rand_i32();
        switch (trial % 4U) {
        case 0: /* full range: most combinations beyond capacity -> saturation */
            tau_q[r] = x;
            break;
        case 1: /* within capacity for the sum of d axes */
            tau_q[r] = x / (int32_t)(2 * d);
            break;
        case 2: { /* random magnitude, down to a few LSBs */
            const uint32_t sh = (uint32_t)(xorshift64() % 31U);
            tau_q[r] = (q31_t)hf_asr64((int64_t)x, sh);
            break;
        }
        default: { /* the edges */
            const q31_t edges[6] = {HF_Q31_MAX, HF_Q31_MIN, HF_Q31_MAX - 1, HF_Q31_MIN + 1, 0, 1};
            tau_q[r] = edges[xorshift64() % 6U];
            break;
        }
        }
    }
}

static void run_q31_vs_double(const wref_layout_t *L, int32_t fail_k, uint32_t trials,
                              double *max_err_lsb)
{
    const uint32_t d = L->d, n = L->n;
    /* The integer path is exact (int64 sums, one saturation at the end): the only difference
     * allowed is the double reference's own rounding (T built from cos/sin), far below 0.01
     * LSB. */
    const double tol = 0.01;
    double emax = 0.0;
    for (uint32_t trial = 0; trial < trials; ++trial) {
        q31_t tau_q[HF_WALSH_MAX_D], f_q[HF_WALSH_MAX_N];
        double ref[HF_WALSH_MAX_N];
        q31_demand(d, trial, tau_q);
        hf_walsh_alloc_q31(&g_w, tau_q, f_q);
        q31_reference(L, tau_q, fail_k, ref);
        for (uint32_t i = 0; i < n; ++i) {
            const double e = fabs((double)f_q[i] - ref[i]);
            emax = fmax(emax, e);
            if (!(e <= tol)) {
                fail_msg("%s fail %d trial %u f[%u]: q31 %d ref %.1f (err %.1f > %.1f LSB)",
                         L->name, fail_k, trial, i, f_q[i], ref[i], e, tol);
            }
            /* saturation, never wrap: the sign always agrees with a reference beyond 1 LSB */
            if (fabs(ref[i]) > tol) {
                assert_true((f_q[i] > 0) == (ref[i] > 0.0));
            }
        }
        if (fail_k >= 0) {
            assert_int_equal(f_q[fail_k], 0);
        }
#if !HF_REAL_IS_FLOAT
        /* ... and the library's own double path on the same demand, same bound. */
        hf_real_t tau[HF_WALSH_MAX_D], f[HF_WALSH_MAX_N];
        for (uint32_t r = 0; r < d; ++r) {
            tau[r] = hf_q31_to_f64(tau_q[r]) * g_w.fixed.cap[r];
        }
        hf_walsh_alloc(&g_w, tau, f);
        for (uint32_t i = 0; i < n; ++i) {
            const double fd =
                fmin(fmax(f[i] / g_w.fixed.f_full_N * 2147483648.0, -2147483648.0), 2147483647.0);
            assert_true(fabs((double)f_q[i] - fd) <= tol);
        }
#endif
    }
    *max_err_lsb = emax;
}

static void test_walsh__q31_matches_double_over_100k_demands(void **state)
{
    (void)state;
    g_rng = 0xC0FFEEULL;
    const char *names[3] = {"rov_x", "rov_x8", "cube6"};
    for (uint32_t k = 0; k < 3; ++k) {
        const wref_layout_t *L = ref_by_name(names[k]);
        init_ref(L, L->fmax_N);
        assert_true(hf_walsh_q31_supported(&g_w));
        double emax = 0.0;
        run_q31_vs_double(L, -1, k == 0 ? 120000U : 40000U, &emax);
        printf("[q31] %-7s nominal: max |f_q31 - f_double| = %.2g LSB (%u demands)\n", L->name,
               emax, k == 0 ? 120000U : 40000U);
    }
}

static void test_walsh__q31_one_failure_with_additions_matches_double(void **state)
{
    (void)state;
    g_rng = 0xBEEFULL;
    const wref_layout_t *L = ref_by_name("rov_x");
    init_ref(L, L->fmax_N);
    for (int32_t k = 0; k < 4; ++k) {
        assert_int_equal(hf_walsh_set_failed(&g_w, (hf_mask_t)1U << k), HF_OK);
        assert_true(hf_walsh_q31_supported(&g_w));
        double emax = 0.0;
        run_q31_vs_double(L, k, 30000U, &emax);
        printf(
            "[q31] rov_x thruster %d failed: max |f_q31 - f_double| = %.2g LSB (30000 demands)\n",
            k, emax);
    }
}

static void test_walsh__q31_saturates_at_and_beyond_capacity(void **state)
{
    (void)state;
    const wref_layout_t *L = ref_by_name("rov_x");
    init_ref(L, L->fmax_N);
    /* Capacity scaling: cap_j = n |q_j| f_full (4 * 0.7071 * 750 N for surge). */
    assert_true(fabs((double)g_w.fixed.cap[0] - 4.0 * sqrt(0.5) * 750.0) < 1e-2);
    assert_true(g_w.fixed.f_full_N == HF_R(750.0));
    /* Pure surge at full capacity: every thrust is +-1 (saturated to MAX / MIN). */
    q31_t tau_q[3] = {HF_Q31_MAX, 0, 0}, f_q[4];
    hf_walsh_alloc_q31(&g_w, tau_q, f_q);
    assert_true(f_q[0] == HF_Q31_MAX && f_q[1] == HF_Q31_MAX);
    assert_true(f_q[2] == -HF_Q31_MAX && f_q[3] == -HF_Q31_MAX);
    tau_q[0] = HF_Q31_MIN;
    hf_walsh_alloc_q31(&g_w, tau_q, f_q);
    assert_int_equal(f_q[0], HF_Q31_MIN);
    assert_int_equal(f_q[2], HF_Q31_MAX);
    /* All axes at +-capacity: |f| would be 3 -> saturates with the right sign, not wraps. */
    const q31_t e[2] = {HF_Q31_MAX, HF_Q31_MIN};
    for (uint32_t m = 0; m < 8; ++m) {
        for (uint32_t r = 0; r < 3; ++r) {
            tau_q[r] = e[(m >> r) & 1U];
        }
        double ref[4];
        q31_reference(L, tau_q, -1, ref);
        hf_walsh_alloc_q31(&g_w, tau_q, f_q);
        for (uint32_t i = 0; i < 4; ++i) {
            assert_true(fabs((double)f_q[i] - ref[i]) <= 0.01);
        }
    }
    /* A real demand beyond capacity converts to full scale (hf_q31_from_real saturates). */
    tau_q[0] = hf_q31_from_real(HF_R(3.0) * g_w.fixed.cap[0] / g_w.fixed.cap[0]); /* 3 cap */
    tau_q[1] = hf_q31_from_real(-HF_R(5.0));
    tau_q[2] = 0;
    assert_int_equal(tau_q[0], HF_Q31_MAX);
    assert_int_equal(tau_q[1], HF_Q31_MIN);
    hf_walsh_alloc_q31(&g_w, tau_q, f_q);
    {
        double ref[4];
        q31_reference(L, tau_q, -1, ref);
        for (uint32_t i = 0; i < 4; ++i) {
            assert_true(fabs((double)f_q[i] - ref[i]) <= 0.01);
        }
        /* rows X = [1 1 -1 -1], Y = [1 -1 -1 1]: MAX + MIN = -1, MAX - MIN saturates, ... */
        assert_int_equal(f_q[0], -1);
        assert_int_equal(f_q[1], HF_Q31_MAX);
        assert_int_equal(f_q[2], 1);
        assert_int_equal(f_q[3], HF_Q31_MIN);
    }
    /* With one failure the correction doubles the range; still saturates. */
    assert_int_equal(hf_walsh_set_failed(&g_w, 0x2U), HF_OK);
    for (uint32_t m = 0; m < 8; ++m) {
        for (uint32_t r = 0; r < 3; ++r) {
            tau_q[r] = e[(m >> r) & 1U];
        }
        double ref[4];
        q31_reference(L, tau_q, 1, ref);
        hf_walsh_alloc_q31(&g_w, tau_q, f_q);
        for (uint32_t i = 0; i < 4; ++i) {
            assert_true(fabs((double)f_q[i] - ref[i]) <= 0.01);
        }
        assert_int_equal(f_q[1], 0);
    }
}

static void test_walsh__q31_step_clamps_and_reports_achieved_tau(void **state)
{
    (void)state;
    const wref_layout_t *L = ref_by_name("rov_x");
    g_rng = 4242;
    /* variants: rows X and N negated (negative q_j) or not; thruster 2 failed or not */
    for (uint32_t var = 0; var < 4U; ++var) {
        const double sgn[3] = {(var & 1U) ? -1.0 : 1.0, 1.0, (var & 1U) ? -1.0 : 1.0};
        cfg_from_ref(&g_cfg, L, 750.0);
        for (uint32_t r = 0; r < 3; ++r) {
            for (uint32_t i = 0; i < 4; ++i) {
                g_cfg.t[r][i] = (hf_real_t)(sgn[r] * L->t[r][i]);
            }
        }
        g_cfg.max_rev_N[0] = HF_R(375.0); /* half the full scale in reverse */
        assert_int_equal(hf_walsh_init(&g_w, &g_cfg), HF_OK);
        const hf_mask_t failed = (var & 2U) ? 0x4U : 0U;
        assert_int_equal(hf_walsh_set_failed(&g_w, failed), HF_OK);
        for (uint32_t trial = 0; trial < 10000; ++trial) {
            q31_t tau_q[3];
            q31_demand(3, trial, tau_q);
            hf_walsh_q31_output_t out;
            hf_walsh_step_q31(&g_w, tau_q, &out);
            assert_int_equal(out.status, HF_OK);
            assert_false(out.used_real);
            assert_true(out.f[0] >= -(HF_Q31_MAX / 2) - 1);
            if (failed != 0U) {
                assert_int_equal(out.f[2], 0);
            }
            for (uint32_t i = 0; i < 4; ++i) {
                if ((out.saturated >> i) & 1U) { /* flagged thrusts sit on a limit */
                    assert_true(out.f[i] == g_w.fixed.lim_fwd[i] ||
                                out.f[i] == -g_w.fixed.lim_rev[i]);
                }
            }
            /* achieved tau vs the double T f of the clamped Q31 thrusts, per axis capacity */
            for (uint32_t r = 0; r < 3; ++r) {
                double acc = 0.0;
                for (uint32_t i = 0; i < 4; ++i) {
                    acc += sgn[r] * L->t[r][i] * hf_q31_to_f64(out.f[i]) * 750.0;
                }
                const double want = acc / (double)g_w.fixed.cap[r] * 2147483648.0;
                assert_true(fabs((double)out.tau_achieved[r] -
                                 fmin(fmax(want, -2147483648.0), 2147483647.0)) <=
                            (HF_REAL_IS_FLOAT ? 2e-5 * 2147483648.0 : 4.0));
            }
            if (out.saturated == 0U) { /* unsaturated: the demand is met to the f rounding */
                for (uint32_t r = 0; r < 3; ++r) {
                    assert_true(fabs((double)out.tau_achieved[r] - (double)tau_q[r]) <= 1.0);
                }
            }
        }
    }
}

static void test_walsh__q31_unsupported_failure_set_uses_real_path(void **state)
{
    (void)state;
    const wref_layout_t *L = ref_by_name("rov_x");
    init_ref(L, 750.0);
    assert_int_equal(hf_walsh_set_failed(&g_w, 0x3U), HF_E_UNDERACTUATED);
    assert_false(hf_walsh_q31_supported(&g_w));
    q31_t tau_q[3] = {HF_Q31_MAX / 8, -HF_Q31_MAX / 16, HF_Q31_MAX / 32}, f_q[4];
    hf_walsh_alloc_q31(&g_w, tau_q, f_q);
    for (uint32_t i = 0; i < 4; ++i) {
        assert_int_equal(f_q[i], 0); /* documented: unsupported -> zero */
    }
    hf_walsh_q31_output_t out;
    hf_walsh_step_q31(&g_w, tau_q, &out);
    assert_true(out.used_real);
    assert_int_equal(out.status, HF_E_UNDERACTUATED);
    assert_int_equal(out.f[0], 0);
    assert_int_equal(out.f[1], 0);
    /* Same as the real step on the converted demand. */
    hf_real_t tau[3];
    for (uint32_t r = 0; r < 3; ++r) {
        tau[r] = hf_q31_to_real(tau_q[r]) * g_w.fixed.cap[r];
    }
    hf_walsh_output_t ro;
    hf_walsh_step(&g_w, tau, &ro);
    for (uint32_t i = 2; i < 4; ++i) {
        assert_true(fabs(hf_q31_to_f64(out.f[i]) * 750.0 - (double)ro.f_N[i]) <= 1e-3);
    }
    /* Two failures on the cube frame (n - d = 2) also go through the real path. */
    init_ref(ref_by_name("cube6"), 100.0);
    assert_int_equal(hf_walsh_set_failed(&g_w, 0x3U), HF_OK);
    assert_false(hf_walsh_q31_supported(&g_w));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_walsh__matrix_is_orthogonal_and_sequency_ordered),
        cmocka_unit_test(test_walsh__detects_rov_x_rows_signs_and_null_space),
        cmocka_unit_test(test_walsh__refuses_non_walsh_layouts),
        cmocka_unit_test(test_walsh__nominal_equals_numpy_pinv),
        cmocka_unit_test(test_walsh__every_single_failure_keeps_tau_with_failed_thrust_zero),
        cmocka_unit_test(test_walsh__two_failures_on_8x6_handled_or_refused_as_the_maths_says),
        cmocka_unit_test(test_walsh__underactuated_rov_uses_prioritised_least_squares),
        cmocka_unit_test(test_walsh__fallback_priority_is_configurable),
        cmocka_unit_test(test_walsh__too_many_failures_report_underactuated_with_finite_output),
        cmocka_unit_test(test_walsh__set_failed_rejects_bad_masks_and_reset_restores),
        cmocka_unit_test(test_walsh__init_from_cfgmat_rov_matches_reference),
        cmocka_unit_test(test_walsh__step_clamps_to_limits_and_reports_achieved_tau),
        cmocka_unit_test(test_walsh__scale_mode_keeps_the_direction_of_tau),
        cmocka_unit_test(test_walsh__nonfinite_or_huge_input_gives_zero_thrust),
        cmocka_unit_test(test_walsh__q31_matches_double_over_100k_demands),
        cmocka_unit_test(test_walsh__q31_one_failure_with_additions_matches_double),
        cmocka_unit_test(test_walsh__q31_saturates_at_and_beyond_capacity),
        cmocka_unit_test(test_walsh__q31_step_clamps_and_reports_achieved_tau),
        cmocka_unit_test(test_walsh__q31_unsupported_failure_set_uses_real_path),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
