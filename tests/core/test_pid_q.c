/// @file test_pid_q.c
/// Fixed-point PID (hf_pid_q) against the real-typed one (hf_pid) over tables of inputs:
/// random sequences across the whole Q15 range with the full-scale edges, the three modes,
/// conditional integration; saturation at the edges; the staircase; configuration limits.
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hf_math.h"
#include "hf_pid.h"
#include "hf_pid_q.h"

static uint64_t rs = 88172645463325252ULL;
static uint32_t rnd32(void)
{
    rs ^= rs << 13;
    rs ^= rs >> 7;
    rs ^= rs << 17;
    return (uint32_t)(rs >> 32);
}

/* A Q15 sample: mostly uniform, sometimes a full-scale edge or zero. */
static q15_t rnd_q15(void)
{
    const uint32_t k = rnd32() % 16U;
    if (k == 0U) {
        return HF_Q15_MAX;
    }
    if (k == 1U) {
        return HF_Q15_MIN;
    }
    if (k == 2U) {
        return 0;
    }
    return (q15_t)(int32_t)((int32_t)(rnd32() % 65536U) - 32768);
}

/* Tanker-like axis scales: 50 m, 0.5 m/s, 2 MN (surge), 2 MN, 1e9 N m. */
static hf_pid_q_config_t tanker_qcfg(hf_pid_mode_t mode)
{
    hf_pid_q_config_t q;
    memset(&q, 0, sizeof q);
    q.pid.n_axes = 3;
    q.pid.mode = mode;
    q.pid.dt_s = HF_R(0.1);
    q.pid.ti_s = HF_R(100.0);
    const double kp[3] = {5.1e4, 7.6e4, 3.5e8}, kd[3] = {4.4e6, 6.6e6, 3.1e9};
    const double ki[3] = {5.1e2, 7.6e2, 3.6e6};
    const double efs[3] = {50.0, 50.0, 0.5}, dfs[3] = {0.5, 0.5, 0.01};
    const double tfs[3] = {2.0e6, 2.0e6, 1.0e9};
    for (int a = 0; a < 3; ++a) {
        q.pid.kp[a] = (hf_real_t)kp[a];
        q.pid.kd[a] = (hf_real_t)kd[a];
        q.pid.ki[a] = (hf_real_t)ki[a];
        q.e_fs[a] = (hf_real_t)efs[a];
        q.e_dot_fs[a] = (hf_real_t)dfs[a];
        q.tau_fs[a] = (hf_real_t)tfs[a];
        q.pid.fi_max[a] = (hf_real_t)(0.5 * tfs[a]);
        q.pid.tau_max[a] = (hf_real_t)tfs[a];
    }
    return q;
}

/* Reference: the real PID on the dequantised inputs, output clamped to tau_fs, in Q15. */
static int32_t ref_q15(hf_real_t tau, hf_real_t fs)
{
    const double y = (double)tau / (double)fs * 32768.0;
    const double r = floor(y + 0.5);
    return r > 32767.0 ? 32767 : (r < -32768.0 ? -32768 : (int32_t)r);
}

typedef struct {
    int max_lsb;
    double max_fi_err; /* |F_I q - F_I ref| / tau_fs */
    uint32_t edges;
    uint32_t saturated_outputs;
} cmp_t;

static cmp_t compare(const hf_pid_q_config_t *qc, int ticks, int with_sat)
{
    hf_pid_q_t q;
    hf_pid_t r;
    assert_int_equal(hf_pid_q_init(&q, qc), HF_OK);
    assert_int_equal(hf_pid_init(&r, &qc->pid), HF_OK);
    cmp_t c = {0, 0.0, 0, 0};
    /* Slowly varying error (random walk) so that the integral builds up, plus noise. */
    int32_t walk[3] = {0, 0, 0};
    for (int k = 0; k < ticks; ++k) {
        hf_pid_q_input_t qi;
        hf_pid_input_t ri;
        memset(&qi, 0, sizeof qi);
        memset(&ri, 0, sizeof ri);
        for (uint32_t a = 0; a < qc->pid.n_axes; ++a) {
            walk[a] += (int32_t)(rnd32() % 2001U) - 1000;
            walk[a] = walk[a] > 32767 ? 32767 : (walk[a] < -32768 ? -32768 : walk[a]);
            qi.e[a] = (k % 97 == 5) ? rnd_q15() : (q15_t)walk[a];
            qi.e_dot[a] = rnd_q15();
            qi.sat_dir[a] = with_sat ? (int8_t)((int32_t)(rnd32() % 3U) - 1) : 0;
            ri.e[a] = (hf_real_t)qi.e[a] / HF_R(32768.0) * qc->e_fs[a];
            ri.e_dot[a] = (hf_real_t)qi.e_dot[a] / HF_R(32768.0) * qc->e_dot_fs[a];
            ri.sat_dir[a] = qi.sat_dir[a];
        }
        hf_pid_q_output_t qo;
        hf_pid_output_t ro;
        hf_pid_q_step(&q, &qi, &qo);
        hf_pid_step(&r, &ri, &ro);
        assert_true(qo.window_edge == ro.window_edge);
        c.edges += qo.window_edge ? 1U : 0U;
        for (uint32_t a = 0; a < qc->pid.n_axes; ++a) {
            const int32_t want = ref_q15(ro.tau[a], qc->tau_fs[a]);
            const int d = abs((int)qo.tau_q15[a] - (int)want);
            c.max_lsb = d > c.max_lsb ? d : c.max_lsb;
            if (qo.tau_q15[a] == HF_Q15_MAX || qo.tau_q15[a] == HF_Q15_MIN) {
                c.saturated_outputs++;
            }
            const double fe =
                fabs(hf_q31_to_f64(qo.f_i[a]) - (double)ro.f_i[a] / (double)qc->tau_fs[a]);
            c.max_fi_err = fmax(c.max_fi_err, fe);
        }
    }
    assert_int_equal(q.n_sat_held, r.n_sat_held);
    return c;
}

static void test_pid_q__matches_real_pid_over_random_tables(void **state)
{
    (void)state;
    const hf_pid_mode_t modes[3] = {HF_PID_WINDOWED, HF_PID_CLASSIC, HF_PID_PD};
    const char *names[3] = {"windowed", "classic", "pd"};
    for (int m = 0; m < 3; ++m) {
        for (int sat = 0; sat < 2; ++sat) {
            const hf_pid_q_config_t qc = tanker_qcfg(modes[m]);
            const cmp_t c = compare(&qc, 20000, sat);
            printf("%-8s sat %d: max |q15 - ref| %d LSB, max |F_I err| %.2e of full scale, %u "
                   "edges, %u saturated outputs\n",
                   names[m], sat, c.max_lsb, c.max_fi_err, (unsigned)c.edges,
                   (unsigned)c.saturated_outputs);
            assert_true(c.max_lsb <= 1);
            /* F_I: at most half a Q31 LSB (2^-32) per rounding, one per window (WINDOWED)
             * or per tick (CLASSIC), plus the reference's own rounding. */
            const double roundings = modes[m] == HF_PID_CLASSIC ? 20000.0 : 20.0;
            const double fi_tol = roundings * ldexp(1.0, -32) + (HF_REAL_IS_FLOAT ? 1e-5 : 1e-9);
            assert_true(c.max_fi_err <= fi_tol);
            assert_true(c.saturated_outputs > 0U); /* the edges were exercised */
            if (modes[m] == HF_PID_WINDOWED) {
                assert_int_equal(c.edges, (20000 - 1) / 1000); /* edges at ticks 1000, 2000.. */
            }
        }
    }
}

static void test_pid_q__rov_gains_match_too(void **state)
{
    (void)state;
    /* ROV scales: 5 m, 1 m/s, 1500 N; kp e_fs / tau_fs = 2.7 (> 1: exponent > 0). */
    hf_pid_q_config_t qc = tanker_qcfg(HF_PID_WINDOWED);
    const double kp[3] = {800, 800, 300}, kd[3] = {600, 700, 120}, ki[3] = {40, 40, 15};
    qc.pid.dt_s = HF_R(0.05);
    qc.pid.ti_s = HF_R(10.0);
    for (int a = 0; a < 3; ++a) {
        qc.pid.kp[a] = (hf_real_t)kp[a];
        qc.pid.kd[a] = (hf_real_t)kd[a];
        qc.pid.ki[a] = (hf_real_t)ki[a];
        qc.e_fs[a] = HF_R(5.0);
        qc.e_dot_fs[a] = HF_R(1.0);
        qc.tau_fs[a] = HF_R(1500.0);
        qc.pid.fi_max[a] = HF_R(750.0);
    }
    const cmp_t c = compare(&qc, 20000, 1);
    printf("rov: max |q15 - ref| %d LSB, max |F_I err| %.2e\n", c.max_lsb, c.max_fi_err);
    assert_true(c.max_lsb <= 1);
    assert_true(c.max_fi_err < (HF_REAL_IS_FLOAT ? 1e-5 : 1e-8));
}

static void test_pid_q__saturates_at_full_scale_never_wraps(void **state)
{
    (void)state;
    hf_pid_q_config_t qc = tanker_qcfg(HF_PID_PD);
    qc.pid.n_axes = 1;
    qc.pid.kp[0] = HF_R(4.0) * qc.tau_fs[0] / qc.e_fs[0]; /* g_p = 4 */
    qc.pid.kd[0] = HF_R(4.0) * qc.tau_fs[0] / qc.e_dot_fs[0];
    hf_pid_q_t q;
    assert_int_equal(hf_pid_q_init(&q, &qc), HF_OK);
    const q15_t e[4] = {HF_Q15_MAX, HF_Q15_MIN, HF_Q15_MAX, HF_Q15_MIN};
    const q15_t d[4] = {HF_Q15_MAX, HF_Q15_MIN, HF_Q15_MIN, HF_Q15_MAX};
    /* Full scale both ways saturates; the mixed cases cancel exactly: 4 (32767 - 32768) =
     * -4 Q15 LSB either way round. */
    const q31_t want31[4] = {HF_Q31_MAX, HF_Q31_MIN, -4 * 65536, -4 * 65536};
    for (int k = 0; k < 4; ++k) {
        hf_pid_q_input_t in = {{e[k]}, {d[k]}, {0}};
        hf_pid_q_output_t out;
        hf_pid_q_step(&q, &in, &out);
        assert_int_equal(out.tau_q31[0], want31[k]);
    }
    /* Just below saturation: 8191 * 4 = 32764 LSB, exact. */
    hf_pid_q_input_t in = {{8191}, {0}, {0}};
    hf_pid_q_output_t out;
    hf_pid_q_step(&q, &in, &out);
    assert_int_equal(out.tau_q15[0], 32764);
}

static void test_pid_q__staircase_is_exact(void **state)
{
    (void)state;
    /* g_i = ki/ti dt e_fs/tau_fs = 0.5 * 2^-10 exactly: a window of 1000 samples of e_q = 1000
     * gives F_I = 1000 * 1000 * 2^-11 * 2^16 Q31 LSB = 3.2e7 LSB exactly. */
    hf_pid_q_config_t qc = tanker_qcfg(HF_PID_WINDOWED);
    qc.pid.n_axes = 1;
    qc.pid.kp[0] = HF_R(0.0);
    qc.pid.kd[0] = HF_R(0.0);
    qc.e_fs[0] = HF_R(1.0);
    qc.tau_fs[0] = HF_R(1.0);
    qc.pid.fi_max[0] = HF_R(1.0);
    qc.pid.ki[0] = (hf_real_t)(100.0 / 0.1 / 2048.0); /* ki/ti dt = 2^-11 */
    hf_pid_q_t q;
    assert_int_equal(hf_pid_q_init(&q, &qc), HF_OK);
    hf_pid_q_input_t in = {{1000}, {0}, {0}};
    hf_pid_q_output_t out;
    for (int k = 0; k < 1000; ++k) {
        hf_pid_q_step(&q, &in, &out);
        assert_int_equal(out.f_i[0], 0);
    }
    in.e[0] = 0;
    hf_pid_q_step(&q, &in, &out);
    assert_true(out.window_edge);
    assert_int_equal(out.f_i[0], 1000 * 1000 * 32);
    for (int k = 0; k < 999; ++k) {
        hf_pid_q_step(&q, &in, &out);
        assert_int_equal(out.f_i[0], 1000 * 1000 * 32);
    }
}

static void test_pid_q__init_rejects_out_of_range(void **state)
{
    (void)state;
    hf_pid_q_t q;
    hf_pid_q_config_t qc = tanker_qcfg(HF_PID_WINDOWED);
    assert_int_equal(hf_pid_q_init(NULL, &qc), HF_E_ARG);
    assert_int_equal(hf_pid_q_init(&q, NULL), HF_E_ARG);
    qc.pid.kp[0] = HF_R(40000.0) * qc.tau_fs[0] / qc.e_fs[0]; /* g_p = 40000 >= 2^15 */
    assert_int_equal(hf_pid_q_init(&q, &qc), HF_E_RANGE);
    qc = tanker_qcfg(HF_PID_WINDOWED);
    qc.pid.fi_max[1] = qc.tau_fs[1] * HF_R(2.0);
    assert_int_equal(hf_pid_q_init(&q, &qc), HF_E_RANGE);
    qc = tanker_qcfg(HF_PID_WINDOWED);
    qc.e_fs[2] = HF_R(0.0);
    assert_int_equal(hf_pid_q_init(&q, &qc), HF_E_RANGE);
    qc = tanker_qcfg(HF_PID_WINDOWED);
    qc.pid.ti_s = HF_R(10000.0); /* 100000 ticks */
    assert_int_equal(hf_pid_q_init(&q, &qc), HF_E_CAPACITY);
    qc = tanker_qcfg(HF_PID_WINDOWED);
    qc.pid.kd[0] = (hf_real_t)NAN;
    assert_int_equal(hf_pid_q_init(&q, &qc), HF_E_ARG);
    /* The failed state outputs zeros. */
    hf_pid_q_input_t in = {{1000, 1000, 1000}, {0, 0, 0}, {0, 0, 0}};
    hf_pid_q_output_t out;
    hf_pid_q_step(&q, &in, &out);
    assert_int_equal(out.tau_q31[0], 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pid_q__matches_real_pid_over_random_tables),
        cmocka_unit_test(test_pid_q__rov_gains_match_too),
        cmocka_unit_test(test_pid_q__saturates_at_full_scale_never_wraps),
        cmocka_unit_test(test_pid_q__staircase_is_exact),
        cmocka_unit_test(test_pid_q__init_rejects_out_of_range),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
