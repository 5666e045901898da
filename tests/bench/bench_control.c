/// @file bench_control.c
/// Control benchmarks: the controller tick and its parts.
///
///  control.<f64|f32>.tick.tanker   hf_controller_step, [DP-tanker] tanker (6 thrusters, minimum-
///      power allocation, EKF, windowed PID), DP 1 m / 0.5 m / 0.2 deg off the set point,
///      64 noisy measurements cycled. Target: <= 50,000 instructions per tick.
///  control.<f64|f32>.tick.rov      the same for the ROV (Walsh allocation, depth loop).
///  control.<f64|f32>.tick.rov_failed  ROV with thruster 3 failed (Walsh null space).
///  control.<f64|f32>.ekf.step      hf_ekf_step alone (tanker tuning).
///  control.<f64|f32>.pid.step      hf_pid_step, 3 axes, windowed.
///  control.<f64|f32>.guid.step     hf_guid_step, DP reference model after a set-point jump.
///  control.q.pid.step              hf_pid_q_step, 3 axes (fixed point; f64 program only).
/// Checks: determinism and command limits (ticks), the LF-error ratio on synthetic data (EKF),
/// the eq. 16 staircase (PID), the reference model's limits (guidance), the fixed PID within
/// 1 LSB of the real one.
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hf_bench.h"
#include "hf_controller.h"
#include "hf_math.h"
#include "hf_pid_q.h"
#include "hf_test_vessels.h"

#define PI_D 3.14159265358979323846
#define DEG  (PI_D / 180.0)
#define NIN  64

static uint64_t rng_s = 0x1234567ULL;
static double urand(void)
{
    rng_s ^= rng_s >> 12;
    rng_s ^= rng_s << 25;
    rng_s ^= rng_s >> 27;
    return ((double)((rng_s * 2685821657736338717ULL) >> 11) + 0.5) / 9007199254740992.0;
}
static double nrand(void)
{
    return sqrt(-2.0 * log(urand())) * cos(2.0 * PI_D * urand());
}

/* ---- controller ticks ---------------------------------------------------------------------- */
typedef struct {
    int rov;
    hf_mask_t ready;
    hf_vessel_t v;
    hf_controller_t ctl;
    hf_controller_input_t in[NIN];
    hf_controller_output_t out;
} tick_ctx_t;

static tick_ctx_t tk_tanker = {.rov = 0, .ready = 0x3F};
static tick_ctx_t tk_rov = {.rov = 1, .ready = 0x3F};
static tick_ctx_t tk_rov_failed = {.rov = 1, .ready = 0x3B};

static int tick_start(tick_ctx_t *c)
{
    hf_controller_config_t cfg;
    if (c->rov) {
        c->v = hf_test_rov();
    } else {
        c->v = hf_test_tanker();
    }
    const hf_real_t dt = c->rov ? HF_R(0.05) : HF_R(0.1);
    if (hf_controller_config_default(&cfg, &c->v, dt) != HF_OK ||
        hf_controller_init(&c->ctl, &c->v, &cfg) != HF_OK) {
        return 1;
    }
    /* Set point: the controlled point at the origin; the vessel measured 1 m, 0.5 m and
     * 0.2 deg off it (with noise), so every part of the tick has work to do. */
    const hf_real_t sp[3] = {HF_R(0.0), HF_R(0.0), HF_R(0.0)};
    (void)hf_controller_set_point(&c->ctl, sp);
    (void)hf_controller_set_depth(&c->ctl, HF_R(2.0));
    const double cpx = (double)c->v.control_point_m[0];
    rng_s = 42;
    for (int k = 0; k < NIN; ++k) {
        hf_controller_input_t *in = &c->in[k];
        memset(in, 0, sizeof *in);
        in->z[0] = (hf_real_t)(-cpx + 1.0 + 0.1 * nrand());
        in->z[1] = (hf_real_t)(0.5 + 0.1 * nrand());
        in->z[2] = (hf_real_t)(0.2 * DEG + 0.05 * DEG * nrand());
        in->z_valid = true;
        in->depth_m = (hf_real_t)(1.5 + 0.02 * nrand());
        in->depth_valid = true;
        in->ready = c->ready;
    }
    return 0;
}

static int tick_setup(void *vctx)
{
    return tick_start(vctx);
}

static void tick_run(void *vctx, uint32_t i)
{
    tick_ctx_t *c = vctx;
    hf_controller_step(&c->ctl, &c->in[i % NIN], &c->out);
    hf_bench_consume((double)c->out.thr.cmd[0].thrust_N);
}

/* Check: 2000 ticks from a fresh start twice give the same commands bit for bit, every
 * command within its rating, and the controller is running (ready, thrust commanded). */
static int tick_check(void *vctx, char *note, size_t cap)
{
    tick_ctx_t *c = vctx;
    static hf_real_t first[2000][HF_MAX_THRUSTERS];
    int bad = 0;
    double max_f = 0.0;
    for (int pass = 0; pass < 2; ++pass) {
        if (tick_start(c) != 0) {
            return 1;
        }
        for (int k = 0; k < 2000; ++k) {
            hf_controller_step(&c->ctl, &c->in[k % NIN], &c->out);
            for (uint32_t t = 0; t < c->v.n_thrusters; ++t) {
                const hf_real_t f = c->out.thr.cmd[t].thrust_N;
                if (!hf_isfinite(f) || f > c->v.thr[t].max_fwd_N * HF_R(1.00001) ||
                    f < -c->v.thr[t].max_rev_N * HF_R(1.00001)) {
                    bad = 1;
                }
                if (pass == 0) {
                    first[k][t] = f;
                } else if (memcmp(&first[k][t], &f, sizeof f) != 0) {
                    bad = 1;
                }
                max_f = fmax(max_f, fabs((double)f));
            }
        }
    }
    const int ok = !bad && c->out.st.ready && max_f > 0.0;
    snprintf(note, cap, "2x2000 ticks bit-identical, within limits, max|thrust| %.3g N", max_f);
    (void)tick_start(c); /* leave it as setup does */
    return ok ? 0 : 1;
}

/* ---- EKF step ------------------------------------------------------------------------------ */
typedef struct {
    hf_ekf_t ekf;
    hf_ekf_input_t in[NIN];
    hf_ekf_output_t out;
} ekf_ctx_t;
static ekf_ctx_t ek;

static int ekf_setup(void *vctx)
{
    ekf_ctx_t *c = vctx;
    hf_vessel_t v;
    v = hf_test_tanker();
    hf_ekf_config_t cfg;
    if (hf_ekf_config_default(&cfg, &v, HF_R(0.1)) != HF_OK ||
        hf_ekf_init(&c->ekf, &cfg) != HF_OK) {
        return 1;
    }
    rng_s = 7;
    for (int k = 0; k < NIN; ++k) {
        for (int j = 0; j < 3; ++j) {
            c->in[k].z[j] = (hf_real_t)((j < 2 ? 0.3 : 0.01) * nrand());
            c->in[k].tau_prev[j] = (hf_real_t)((j < 2 ? 1e5 : 1e7) * nrand());
        }
        c->in[k].z_valid = true;
    }
    return 0;
}

static void ekf_run(void *vctx, uint32_t i)
{
    ekf_ctx_t *c = vctx;
    hf_ekf_step(&c->ekf, &c->in[i % NIN], &c->out);
    hf_bench_consume((double)c->out.eta[0]);
}

/* Check: a stationary vessel with 0.5 m WF oscillation + 0.3 m noise; the LF estimate's RMS
 * deviation must be well under 30 % of the raw one. */
static int ekf_check(void *vctx, char *note, size_t cap)
{
    ekf_ctx_t *c = vctx;
    if (ekf_setup(c) != 0) {
        return 1;
    }
    double se_lf = 0.0, se_raw = 0.0;
    const double w0 = 2.0 * PI_D / 8.64;
    for (int k = 0; k < 12000; ++k) {
        hf_ekf_input_t in;
        const double t = 0.1 * k;
        in.z[0] = (hf_real_t)(0.5 * sqrt(2.0) * sin(w0 * t) + 0.3 * nrand());
        in.z[1] = (hf_real_t)(0.3 * nrand());
        in.z[2] = HF_R(0.0);
        in.z_valid = true;
        in.tau_prev[0] = in.tau_prev[1] = in.tau_prev[2] = HF_R(0.0);
        hf_ekf_step(&c->ekf, &in, &c->out);
        if (k >= 3000) {
            se_lf += (double)c->out.eta[0] * (double)c->out.eta[0];
            se_raw += (double)in.z[0] * (double)in.z[0];
        }
    }
    const double ratio = sqrt(se_lf / se_raw);
    snprintf(note, cap, "LF/raw rms %.3f (issue: <= 0.3)", ratio);
    (void)ekf_setup(c);
    return ratio <= 0.3 ? 0 : 1;
}

/* ---- PID step ------------------------------------------------------------------------------ */
typedef struct {
    hf_pid_t pid;
    hf_pid_input_t in[NIN];
    hf_pid_output_t out;
} pid_ctx_t;
static pid_ctx_t pk;

static hf_pid_config_t tanker_pid_cfg(void)
{
    hf_vessel_t v;
    v = hf_test_tanker();
    hf_pid_config_t pc;
    memset(&pc, 0, sizeof pc);
    pc.n_axes = 3;
    pc.mode = HF_PID_WINDOWED;
    pc.dt_s = HF_R(0.1);
    pc.ti_s = v.gains.ti_s;
    for (int j = 0; j < 3; ++j) {
        pc.kp[j] = v.gains.kp[j];
        pc.kd[j] = v.gains.kd[j];
        pc.ki[j] = v.gains.ki[j];
        pc.fi_max[j] = j < 2 ? HF_R(2e6) : HF_R(1e9);
        pc.tau_max[j] = pc.fi_max[j];
    }
    return pc;
}

static int pid_setup(void *vctx)
{
    pid_ctx_t *c = vctx;
    const hf_pid_config_t pc = tanker_pid_cfg();
    if (hf_pid_init(&c->pid, &pc) != HF_OK) {
        return 1;
    }
    rng_s = 9;
    for (int k = 0; k < NIN; ++k) {
        for (int j = 0; j < 3; ++j) {
            c->in[k].e[j] = (hf_real_t)(j < 2 ? nrand() : 0.01 * nrand());
            c->in[k].e_dot[j] = (hf_real_t)(j < 2 ? 0.01 * nrand() : 1e-4 * nrand());
            c->in[k].sat_dir[j] = 0;
        }
    }
    return 0;
}

static void pid_run(void *vctx, uint32_t i)
{
    pid_ctx_t *c = vctx;
    hf_pid_step(&c->pid, &c->in[i % NIN], &c->out);
    hf_bench_consume((double)c->out.tau[0]);
}

/* Check: constant e = 1 m for one window, then F_I = K_I * 1 m = 510 N (eq. 16). */
static int pid_check(void *vctx, char *note, size_t cap)
{
    pid_ctx_t *c = vctx;
    const hf_pid_config_t pc = tanker_pid_cfg();
    if (hf_pid_init(&c->pid, &pc) != HF_OK) {
        return 1;
    }
    hf_pid_input_t in;
    memset(&in, 0, sizeof in);
    in.e[0] = HF_R(1.0);
    for (int k = 0; k <= 1000; ++k) {
        hf_pid_step(&c->pid, &in, &c->out);
    }
    const double err = fabs((double)c->out.f_i[0] - 510.0);
    snprintf(note, cap, "F_I after one window %.6g N (eq. 16: 510)", (double)c->out.f_i[0]);
    (void)pid_setup(c);
    return err < 1e-2 ? 0 : 1;
}

/* ---- guidance step ------------------------------------------------------------------------- */
typedef struct {
    hf_guid_t g;
    hf_guid_output_t out;
} guid_ctx_t;
static guid_ctx_t gk;

static int guid_setup(void *vctx)
{
    guid_ctx_t *c = vctx;
    hf_vessel_t v;
    v = hf_test_tanker();
    hf_guid_config_t gc;
    if (hf_guid_config_default(&gc, &v, HF_R(0.1)) != HF_OK || hf_guid_init(&c->g, &gc) != HF_OK) {
        return 1;
    }
    const hf_real_t sp[3] = {HF_R(1.0e6), HF_R(-1.0e6), HF_R(3.0)}; /* never reached */
    return hf_guid_set_point(&c->g, sp) == HF_OK ? 0 : 1;
}

static void guid_run(void *vctx, uint32_t i)
{
    guid_ctx_t *c = vctx;
    static const hf_guid_input_t in = {{HF_R(0.0), HF_R(0.0), HF_R(0.0)}, HF_R(0.0)};
    (void)i;
    hf_guid_step(&c->g, &in, &c->out);
    hf_bench_consume((double)c->out.eta_d[0]);
}

static int guid_check(void *vctx, char *note, size_t cap)
{
    guid_ctx_t *c = vctx;
    if (guid_setup(c) != 0) {
        return 1;
    }
    double vmax = 0.0;
    for (int k = 0; k < 20000; ++k) {
        guid_run(c, (uint32_t)k);
        vmax = fmax(vmax, hypot((double)c->out.eta_d_dot[0], (double)c->out.eta_d_dot[1]));
    }
    snprintf(note, cap, "max |v_ref| %.4f m/s (limits 0.5 surge, 0.3 sway)", vmax);
    (void)guid_setup(c);
    return vmax <= hypot(0.5, 0.3) + 1e-6 && vmax > 0.29 ? 0 : 1;
}

#if !HF_REAL_IS_FLOAT
/* ---- fixed-point PID ----------------------------------------------------------------------- */
typedef struct {
    hf_pid_q_t q;
    hf_pid_q_config_t qc;
    hf_pid_q_input_t in[NIN];
    hf_pid_q_output_t out;
} pidq_ctx_t;
static pidq_ctx_t qk;

static int pidq_setup(void *vctx)
{
    pidq_ctx_t *c = vctx;
    memset(&c->qc, 0, sizeof c->qc);
    c->qc.pid = tanker_pid_cfg();
    const double efs[3] = {50.0, 50.0, 0.5}, dfs[3] = {0.5, 0.5, 0.01};
    for (int j = 0; j < 3; ++j) {
        c->qc.e_fs[j] = (hf_real_t)efs[j];
        c->qc.e_dot_fs[j] = (hf_real_t)dfs[j];
        c->qc.tau_fs[j] = c->qc.pid.tau_max[j];
        c->qc.pid.fi_max[j] = HF_R(0.5) * c->qc.tau_fs[j];
    }
    if (hf_pid_q_init(&c->q, &c->qc) != HF_OK) {
        return 1;
    }
    rng_s = 11;
    for (int k = 0; k < NIN; ++k) {
        for (int j = 0; j < 3; ++j) {
            c->in[k].e[j] = (q15_t)(int32_t)(2000.0 * nrand());
            c->in[k].e_dot[j] = (q15_t)(int32_t)(2000.0 * nrand());
            c->in[k].sat_dir[j] = 0;
        }
    }
    return 0;
}

static void pidq_run(void *vctx, uint32_t i)
{
    pidq_ctx_t *c = vctx;
    hf_pid_q_step(&c->q, &c->in[i % NIN], &c->out);
    hf_bench_consume((double)c->out.tau_q31[0]);
}

static int pidq_check(void *vctx, char *note, size_t cap)
{
    pidq_ctx_t *c = vctx;
    if (pidq_setup(c) != 0) {
        return 1;
    }
    hf_pid_t r;
    if (hf_pid_init(&r, &c->qc.pid) != HF_OK) {
        return 1;
    }
    int max_lsb = 0;
    for (int k = 0; k < 5000; ++k) {
        const hf_pid_q_input_t *qi = &c->in[k % NIN];
        hf_pid_input_t ri;
        memset(&ri, 0, sizeof ri);
        for (int j = 0; j < 3; ++j) {
            ri.e[j] = (hf_real_t)qi->e[j] / HF_R(32768.0) * c->qc.e_fs[j];
            ri.e_dot[j] = (hf_real_t)qi->e_dot[j] / HF_R(32768.0) * c->qc.e_dot_fs[j];
        }
        hf_pid_output_t ro;
        hf_pid_q_step(&c->q, qi, &c->out);
        hf_pid_step(&r, &ri, &ro);
        for (int j = 0; j < 3; ++j) {
            const double y = floor((double)ro.tau[j] / (double)c->qc.tau_fs[j] * 32768.0 + 0.5);
            const double yc = y > 32767.0 ? 32767.0 : (y < -32768.0 ? -32768.0 : y);
            const int d = (int)fabs((double)c->out.tau_q15[j] - yc);
            max_lsb = d > max_lsb ? d : max_lsb;
        }
    }
    snprintf(note, cap, "max |q15 - real| %d LSB over 5000 ticks", max_lsb);
    (void)pidq_setup(c);
    return max_lsb <= 1 ? 0 : 1;
}
#endif

#define NAME(x) "control." HF_BENCH_REAL "." x

static const hf_bench_case_t cases[] = {
    {NAME("tick.tanker"),
     "tanker DP tick: EKF, reference model, PD+windowed I, minimum power, "
     "thruster mapping",
     tick_setup,
     tick_run,
     tick_check,
     &tk_tanker,
     {{NULL, HF_BENCH_TARGET_ABS_MAX, HF_BENCH_METRIC_IR, 50000.0}}},
    {NAME("tick.rov"),
     "ROV DP tick: EKF, reference model, PD+windowed I, Walsh, depth loop",
     tick_setup,
     tick_run,
     tick_check,
     &tk_rov,
     {{NULL, HF_BENCH_TARGET_NONE, HF_BENCH_METRIC_IR, 0.0}}},
    {NAME("tick.rov_failed"),
     "ROV DP tick with thruster 3 failed (Walsh null space)",
     tick_setup,
     tick_run,
     tick_check,
     &tk_rov_failed,
     {{NULL, HF_BENCH_TARGET_NONE, HF_BENCH_METRIC_IR, 0.0}}},
    {NAME("ekf.step"),
     "EKF wave filter, 15 states, one predict + update",
     ekf_setup,
     ekf_run,
     ekf_check,
     &ek,
     {{NULL, HF_BENCH_TARGET_NONE, HF_BENCH_METRIC_IR, 0.0}}},
    {NAME("pid.step"),
     "PD + windowed anti-windup I, 3 axes",
     pid_setup,
     pid_run,
     pid_check,
     &pk,
     {{NULL, HF_BENCH_TARGET_NONE, HF_BENCH_METRIC_IR, 0.0}}},
    {NAME("guid.step"),
     "DP reference model, 3 axes, velocity-limited",
     guid_setup,
     guid_run,
     guid_check,
     &gk,
     {{NULL, HF_BENCH_TARGET_NONE, HF_BENCH_METRIC_IR, 0.0}}},
#if !HF_REAL_IS_FLOAT
    {"control.q.pid.step",
     "fixed-point PD + windowed I, 3 axes (Q15 in, Q31 out)",
     pidq_setup,
     pidq_run,
     pidq_check,
     &qk,
     {{NULL, HF_BENCH_TARGET_NONE, HF_BENCH_METRIC_IR, 0.0}}},
#endif
};

HF_BENCH_MAIN(cases)
