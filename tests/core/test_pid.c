/// @file test_pid.c
/// PD + windowed anti-windup integral ([DP-tanker] eq. 16) and plain PID (eq. 15): staircase on a
/// known error signal against the analytic window integrals, closed loop on a mass-spring-damper
/// against the analytic steady state, windup under actuator saturation, bad input.
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hf_math.h"
#include "hf_pid.h"

#if HF_REAL_IS_FLOAT
#define TOL_REL 1e-4
#else
#define TOL_REL 1e-10
#endif

static hf_pid_config_t base_cfg(hf_pid_mode_t mode)
{
    hf_pid_config_t c = {0};
    c.n_axes = 1;
    c.mode = mode;
    c.dt_s = HF_R(0.1);
    c.ti_s = HF_R(10.0);
    c.kp[0] = HF_R(800.0);
    c.kd[0] = HF_R(600.0);
    c.ki[0] = HF_R(40.0);
    c.fi_max[0] = HF_R(1.0e4);
    c.tau_max[0] = HF_R(1.0e6);
    return c;
}

/* ---- staircase of eq. 16 --------------------------------------------------------------- */

/* Known error: e(t) = a + b t + c sin(w t). Its exact integral over [t0, t1]. */
static const double ka = 0.3, kb = 0.02, kc = 0.5, kw = 0.7;
static double e_of(double t)
{
    return ka + kb * t + kc * sin(kw * t);
}
static double e_int(double t0, double t1)
{
    return ka * (t1 - t0) + 0.5 * kb * (t1 * t1 - t0 * t0) -
           kc / kw * (cos(kw * t1) - cos(kw * t0));
}

static void test_pid__windowed_integral_is_a_staircase_of_window_integrals(void **state)
{
    (void)state;
    hf_pid_config_t c = base_cfg(HF_PID_WINDOWED);
    c.kp[0] = HF_R(0.0);
    c.kd[0] = HF_R(0.0);
    hf_pid_t pid;
    assert_int_equal(hf_pid_init(&pid, &c), HF_OK);
    const double dt = 0.1, ti = 10.0, ki = 40.0;
    /* The sampled (left rectangle) sum differs from the exact integral by at most
     * max|e'| * T_I * dt / 2 per window; max|e'| <= kb + kc kw. */
    const double rect_err = (kb + kc * kw) * ti * dt / 2.0;
    double fi_expect = 0.0;
    double fi_prev = 0.0;
    int edges = 0;
    for (int k = 0; k <= 5 * 100; ++k) {
        const double t = k * dt;
        hf_pid_input_t in = {{(hf_real_t)e_of(t)}, {HF_R(0.0)}, {0}};
        hf_pid_output_t out;
        hf_pid_step(&pid, &in, &out);
        if (k > 0 && k % 100 == 0) {
            /* t = n T_I: F_I += (K_I/T_I) * integral over [t - T_I, t] (eq. 16). */
            ++edges;
            fi_expect += ki / ti * e_int(t - ti, t);
            assert_true(out.window_edge);
            assert_true(fabs((double)out.f_i[0] - fi_expect) <= ki / ti * rect_err * edges);
            assert_true(fabs((double)out.f_i[0] - fi_prev) > 0.1);
        } else {
            /* Constant in between, bit for bit; zero before the first edge. */
            assert_false(out.window_edge);
            assert_true((double)out.f_i[0] == fi_prev);
        }
        assert_true((double)out.tau[0] == (double)out.f_i[0]);
        fi_prev = (double)out.f_i[0];
    }
    assert_int_equal(edges, 5);
    assert_int_equal(pid.n_windows, 5);
    /* The increments are large compared with the tolerance, so the check has teeth. */
    assert_true(fi_expect > 10.0 * ki / ti * rect_err * edges);
}

static void test_pid__windowed_edge_uses_exact_sample_sum(void **state)
{
    (void)state;
    /* Constant error 0.25 m for one window: F_I = ki/ti * 0.25 * ti = ki * 0.25 exactly. */
    hf_pid_config_t c = base_cfg(HF_PID_WINDOWED);
    hf_pid_t pid;
    assert_int_equal(hf_pid_init(&pid, &c), HF_OK);
    hf_pid_output_t out;
    hf_pid_input_t in = {{HF_R(0.25)}, {HF_R(0.0)}, {0}};
    for (int k = 0; k < 100; ++k) {
        hf_pid_step(&pid, &in, &out);
        assert_true(out.f_i[0] == HF_R(0.0));
        assert_true(fabs((double)out.tau[0] - 800.0 * 0.25) < 1e-3);
    }
    in.e[0] = HF_R(0.0);
    hf_pid_step(&pid, &in, &out);
    assert_true(out.window_edge);
    assert_true(fabs((double)out.f_i[0] - 40.0 * 0.25) < 10.0 * TOL_REL);
    assert_true(fabs((double)out.tau[0] - 10.0) < 10.0 * TOL_REL);
}

/* ---- closed loop on a mass-spring-damper ------------------------------------------------ */

typedef struct {
    double m, d, k; /* plant: m x'' + d x' + k x = u + f_dist */
    double f_dist;
    double u_max;                       /* actuator limit (<= 0: none) */
    double f_pulse, t_pulse0, t_pulse1; /* extra force f_pulse for t in [t_pulse0, t_pulse1) */
} plant_t;

typedef struct {
    double final_x;
    double max_x;
    double min_x_after_pulse;
    double t_settle; /* last time |x - x_d| > 0.05 m */
    uint32_t n_sat_held;
} run_t;

/* Closed loop: set point x_d from t = 0, plant integrated with 10 semi-implicit Euler substeps
 * per tick, actuator clamped to +-u_max and reported to the PID as sat_dir (if report_sat). */
static run_t run_loop(const hf_pid_config_t *c, const plant_t *p, double x_d, double t_end,
                      int report_sat)
{
    hf_pid_t pid;
    assert_int_equal(hf_pid_init(&pid, c), HF_OK);
    double x = 0.0, v = 0.0;
    int8_t sat = 0;
    run_t r = {0.0, -1e30, 1e30, 0.0, 0};
    const double dt = (double)c->dt_s;
    const long n = (long)(t_end / dt + 0.5);
    for (long k = 0; k < n; ++k) {
        hf_pid_input_t in = {{(hf_real_t)(x_d - x)}, {(hf_real_t)(-v)}, {report_sat ? sat : 0}};
        hf_pid_output_t out;
        hf_pid_step(&pid, &in, &out);
        double u = (double)out.tau[0];
        sat = 0;
        if (p->u_max > 0.0 && fabs(u) > p->u_max) {
            sat = u > 0.0 ? 1 : -1;
            u = u > 0.0 ? p->u_max : -p->u_max;
        }
        const double t = (double)k * dt;
        const double f = p->f_dist + ((t >= p->t_pulse0 && t < p->t_pulse1) ? p->f_pulse : 0.0);
        for (int s = 0; s < 10; ++s) {
            const double h = dt / 10.0;
            v += h * (u + f - p->d * v - p->k * x) / p->m;
            x += h * v;
        }
        if (x > r.max_x) {
            r.max_x = x;
        }
        if (t >= p->t_pulse1 && x < r.min_x_after_pulse) {
            r.min_x_after_pulse = x;
        }
        if (fabs(x - x_d) > 0.05) {
            r.t_settle = (double)(k + 1) * dt;
        }
    }
    r.final_x = x;
    r.n_sat_held = pid.n_sat_held;
    return r;
}

static void test_pid__msd_reaches_analytic_steady_state_with_integral(void **state)
{
    (void)state;
    const plant_t p = {120.0, 60.0, 200.0, 300.0, 0.0, 0.0, 0.0, 0.0};
    const double x_d = 1.0;
    hf_pid_config_t c = base_cfg(HF_PID_WINDOWED);
    run_t r = run_loop(&c, &p, x_d, 600.0, 0);
    /* With the integral the steady state is the set point. */
    assert_true(fabs(r.final_x - x_d) < 0.01);

    /* PD only: kp (x_d - x) + f = k x  =>  x = (kp x_d + f) / (kp + k), analytic. */
    c.mode = HF_PID_PD;
    r = run_loop(&c, &p, x_d, 600.0, 0);
    const double x_pd = (800.0 * x_d + 300.0) / (800.0 + 200.0);
    assert_true(fabs(r.final_x - x_pd) < 1e-4);
    assert_true(fabs(x_pd - x_d) > 0.1); /* the steady error is real */

    /* The classic PID of eq. 15 also removes it. */
    c.mode = HF_PID_CLASSIC;
    r = run_loop(&c, &p, x_d, 600.0, 0);
    assert_true(fabs(r.final_x - x_d) < 0.01);
}

static void test_pid__plain_pid_winds_up_windowed_recovers_faster(void **state)
{
    (void)state;
    /* Station keeping at x_d = 0 with a 150 N actuator against a constant 30 N push, the
     * integrals settled. From t = 200 s a 150 N gust for 30 s takes the total over the
     * actuator's capacity: the actuator saturates, the vessel is pushed off. The plain PID's
     * integral winds up to its clamp (conventional anti-windup: |F_I| <= the actuator limit)
     * and carries the vessel past the set point after the gust; the windowed integral with
     * conditional integration does not grow in the saturated direction. Overshoot = largest
     * excursion on the far side of the set point after the gust. */
    const plant_t p = {120.0, 60.0, 0.0, 30.0, 150.0, 150.0, 200.0, 230.0};
    const double x_d = 0.0;
    hf_pid_config_t c = base_cfg(HF_PID_CLASSIC);
    c.kp[0] = HF_R(100.0);
    c.kd[0] = HF_R(300.0);
    c.ti_s = HF_R(30.0);
    c.ki[0] = HF_R(60.0); /* K_I / T_I = 2 N/(m s) */
    c.fi_max[0] = HF_R(150.0);
    const run_t classic = run_loop(&c, &p, x_d, 1200.0, 0);
    c.mode = HF_PID_WINDOWED;
    const run_t windowed = run_loop(&c, &p, x_d, 1200.0, 1);
    const double os_classic = x_d - classic.min_x_after_pulse;
    const double os_windowed = x_d - windowed.min_x_after_pulse;
    printf("windup: pushed off to %.2f / %.2f m; overshoot after the gust classic %.3f m "
           "windowed %.3f m; settle (|e| <= 5 cm) classic %.1f s windowed %.1f s; held %u\n",
           classic.max_x, windowed.max_x, os_classic, os_windowed, classic.t_settle,
           windowed.t_settle, (unsigned)windowed.n_sat_held);
    /* Both finally hold the set point. */
    assert_true(fabs(classic.final_x - x_d) < 0.05);
    assert_true(fabs(windowed.final_x - x_d) < 0.05);
    /* The plain PID overshoots by a metre; the windowed one by less than half that, and settles
     * sooner. */
    assert_true(os_classic > 0.8);
    assert_true(os_windowed < 0.5 * os_classic);
    assert_true(windowed.t_settle < classic.t_settle);
    assert_true(windowed.n_sat_held > 0U);
}

/* ---- bad input, limits, configuration ------------------------------------------------------ */

static void test_pid__nan_input_holds_output_and_counts(void **state)
{
    (void)state;
    hf_pid_config_t c = base_cfg(HF_PID_WINDOWED);
    hf_pid_t pid;
    assert_int_equal(hf_pid_init(&pid, &c), HF_OK);
    hf_pid_output_t out;
    hf_pid_input_t in = {{HF_R(0.5)}, {HF_R(0.1)}, {0}};
    hf_pid_step(&pid, &in, &out);
    const hf_real_t tau0 = out.tau[0];
    assert_true(fabs((double)tau0 - (800.0 * 0.5 + 600.0 * 0.1)) < 1e-3);
    in.e[0] = (hf_real_t)NAN;
    hf_pid_step(&pid, &in, &out);
    assert_true(out.tau[0] == tau0);
    in.e[0] = HF_R(0.5);
    in.e_dot[0] = (hf_real_t)INFINITY;
    hf_pid_step(&pid, &in, &out);
    assert_true(out.tau[0] == tau0);
    assert_int_equal(pid.n_bad_input, 2);
    /* The rejected ticks were not integrated: the window holds one sample. */
    assert_int_equal(pid.tick_in_window, 1);
}

static void test_pid__huge_error_is_clamped_to_tau_max(void **state)
{
    (void)state;
    hf_pid_config_t c = base_cfg(HF_PID_CLASSIC);
    c.tau_max[0] = HF_R(750.0);
    c.fi_max[0] = HF_R(100.0);
    hf_pid_t pid;
    assert_int_equal(hf_pid_init(&pid, &c), HF_OK);
    hf_pid_output_t out;
    for (int k = 0; k < 1000; ++k) {
        hf_pid_input_t in = {{HF_R(3.0e38)}, {HF_R(-3.0e38)}, {0}};
        hf_pid_step(&pid, &in, &out);
        assert_true(hf_isfinite(out.tau[0]));
        assert_true(fabs((double)out.tau[0]) <= 750.0);
        assert_true(fabs((double)out.f_i[0]) <= 100.0);
    }
    assert_true(out.f_i[0] == HF_R(100.0));
}

static void test_pid__init_rejects_bad_config(void **state)
{
    (void)state;
    hf_pid_t pid;
    hf_pid_config_t c = base_cfg(HF_PID_WINDOWED);
    assert_int_equal(hf_pid_init(NULL, &c), HF_E_ARG);
    assert_int_equal(hf_pid_init(&pid, NULL), HF_E_ARG);
    c.n_axes = 0;
    assert_int_equal(hf_pid_init(&pid, &c), HF_E_ARG);
    c.n_axes = HF_PID_MAX_AXES + 1;
    assert_int_equal(hf_pid_init(&pid, &c), HF_E_ARG);
    c = base_cfg(HF_PID_WINDOWED);
    c.kp[0] = (hf_real_t)NAN;
    assert_int_equal(hf_pid_init(&pid, &c), HF_E_ARG);
    c = base_cfg(HF_PID_WINDOWED);
    c.ki[0] = HF_R(-1.0);
    assert_int_equal(hf_pid_init(&pid, &c), HF_E_RANGE);
    c = base_cfg(HF_PID_WINDOWED);
    c.ti_s = HF_R(0.05);
    assert_int_equal(hf_pid_init(&pid, &c), HF_E_RANGE);
    c = base_cfg(HF_PID_WINDOWED);
    c.dt_s = HF_R(0.0);
    assert_int_equal(hf_pid_init(&pid, &c), HF_E_RANGE);
    c = base_cfg(HF_PID_WINDOWED);
    c.tau_max[0] = HF_R(0.0);
    assert_int_equal(hf_pid_init(&pid, &c), HF_E_RANGE);
    /* A failed init leaves a state whose step outputs zeros, never garbage. */
    hf_pid_input_t in = {{HF_R(1.0)}, {HF_R(1.0)}, {0}};
    hf_pid_output_t out;
    hf_pid_step(&pid, &in, &out);
    assert_true(out.tau[0] == HF_R(0.0));
}

static void test_pid__cp_error_rotates_into_body_and_wraps_heading(void **state)
{
    (void)state;
    /* Vessel at (10, 20) heading 90 deg, control point 120 m ahead: the BLS is at (10, 140).
     * Desired BLS at (12, 141), heading -179 deg: earth error (2, 1) -> body (1, -2). */
    const hf_real_t pi2 = HF_PI / HF_R(2.0);
    const hf_pid_cp_input_t in = {{HF_R(12.0), HF_R(141.0), HF_R(-179.0) * HF_PI / HF_R(180.0)},
                                  {HF_R(0.0), HF_R(0.1), HF_R(0.0)},
                                  {HF_R(10.0), HF_R(20.0), pi2},
                                  {HF_R(0.0), HF_R(0.0), HF_R(0.001)},
                                  {HF_R(120.0), HF_R(0.0)}};
    hf_pid_input_t pi;
    memset(&pi, 0, sizeof pi);
    pi.sat_dir[0] = 1; /* left alone */
    hf_pid_cp_error(&in, &pi);
    assert_int_equal(pi.sat_dir[0], 1);
    const hf_real_t *e = pi.e, *ed = pi.e_dot;
    const double tol = HF_REAL_IS_FLOAT ? 1e-4 : 1e-12;
    assert_true(fabs((double)e[0] - 1.0) < tol * 200.0);
    assert_true(fabs((double)e[1] + 2.0) < tol * 200.0);
    /* -179 - 90 = -269 deg wraps to +91 deg. */
    assert_true(fabs((double)e[2] - 91.0 * 3.14159265358979323846 / 180.0) < tol);
    /* Earth rate (0, 0.1) is body (0.1, 0); the BLS moves at r * 120 = 0.12 m/s to starboard. */
    assert_true(fabs((double)ed[0] - 0.1) < tol);
    assert_true(fabs((double)ed[1] + 0.12) < tol);
    assert_true(fabs((double)ed[2] + 0.001) < tol);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pid__windowed_integral_is_a_staircase_of_window_integrals),
        cmocka_unit_test(test_pid__windowed_edge_uses_exact_sample_sum),
        cmocka_unit_test(test_pid__msd_reaches_analytic_steady_state_with_integral),
        cmocka_unit_test(test_pid__plain_pid_winds_up_windowed_recovers_faster),
        cmocka_unit_test(test_pid__nan_input_holds_output_and_counts),
        cmocka_unit_test(test_pid__huge_error_is_clamped_to_tau_max),
        cmocka_unit_test(test_pid__init_rejects_bad_config),
        cmocka_unit_test(test_pid__cp_error_rotates_into_body_and_wraps_heading),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
