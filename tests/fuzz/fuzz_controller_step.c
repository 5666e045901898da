/// @file fuzz_controller_step.c
/// libFuzzer harness: hf_controller_step with arbitrary inputs (docs/fuzzing.md).
///
/// The input picks a vessel (the shipped tanker or ROV), a tick period, the PID mode and the
/// feed-forward switches, the allocation method, then a sequence of operations: ticks with an
/// arbitrary hf_controller_input_t (poses, optional sensors, readiness mask, measured angles,
/// NaN / inf / huge values included), set points, depth set points, waypoint tracks and resets.
/// After every tick it checks:
///  - every command of the vessel's thrusters finite and within its thruster's rating, speed
///    and angle range (fuzz_check.h); a thruster not ready commanded zero thrust and speed;
///  - the rate limits: the shaft speed of a ready thruster and every azimuth / rudder angle moved
///    at most rate * dt from the previous command;
///  - the generalised thrusts, tau demand, tau achieved and F_I finite, and the estimate, the
///    control point and the reference finite once the estimator runs.
/// A sanitizer report (ASan, UBSan with -fno-sanitize-recover) is a crash as well.
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_check.h"
#include "fuzz_input.h"
#include "hf_controller.h"

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/// Ticks per input at most (each tick is a full EKF + allocation).
#define MAX_TICKS 200U

static hf_vessel_t g_vessel[2];
static hf_controller_t g_ctl;
static hf_controller_output_t g_out;

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    fz_load_shipped_vessels("fuzz_controller_step", g_vessel);
    return 0;
}

static hf_real_t rr(fz_t *f, double scale)
{
    return (hf_real_t)fz_real(f, scale);
}

static double clampd(double v, double lo, double hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

/// Angle step of a thruster from a to b, the shorter way round for a full-rotation azimuth.
static double angle_step(const hf_thruster_cfg_t *c, double a, double b)
{
    double d = b - a;
    if ((double)c->angle_max_rad - (double)c->angle_min_rad >= 2.0 * 3.14159265358979 - 1e-6) {
        d = fmod(d, 2.0 * 3.14159265358979323846);
        if (d > 3.14159265358979323846) {
            d -= 2.0 * 3.14159265358979323846;
        } else if (d < -3.14159265358979323846) {
            d += 2.0 * 3.14159265358979323846;
        }
    }
    return fabs(d);
}

static void check_finite(const char *what, const hf_real_t *v, unsigned n)
{
    for (unsigned j = 0; j < n; ++j) {
        if (!isfinite((double)v[j])) {
            FZ_FAIL("hf_controller_step: %s[%u] = %g", what, j, (double)v[j]);
        }
    }
}

static void read_input(fz_t *f, uint32_t n_thr, hf_controller_input_t *in)
{
    const uint8_t flags = fz_u8(f);
    in->z_valid = (flags & 1U) != 0U;
    if (in->z_valid) {
        in->z[0] = rr(f, 400.0);
        in->z[1] = rr(f, 400.0);
        in->z[2] = rr(f, 4.0);
    }
    in->depth_valid = (flags & 2U) != 0U;
    if (in->depth_valid) {
        in->depth_m = rr(f, 200.0);
    }
    in->heading_valid = (flags & 4U) != 0U;
    if (in->heading_valid) {
        in->heading_rad = rr(f, 4.0);
    }
    in->vel_valid = (flags & 8U) != 0U;
    if (in->vel_valid) {
        in->vel_body_m_s[0] = rr(f, 5.0);
        in->vel_body_m_s[1] = rr(f, 5.0);
    }
    in->yaw_rate_valid = (flags & 16U) != 0U;
    if (in->yaw_rate_valid) {
        in->yaw_rate_rad_s = rr(f, 1.0);
    }
    if ((flags & 32U) != 0U) {
        in->ready = fz_u32(f); /* any mask, bits beyond the vessel's thrusters included */
    }
    in->angles_valid = (flags & 64U) != 0U;
    if (in->angles_valid) {
        for (uint32_t i = 0; i < n_thr; ++i) {
            in->angle_rad[i] = rr(f, 4.0);
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_t f = fz_make(data, size);
    const uint8_t b0 = fz_u8(&f), b1 = fz_u8(&f);
    hf_vessel_t v = g_vessel[b0 & 1U];
    static const double dts[4] = {0.5, 0.1, 0.05, 1.0};
    const hf_real_t dt = (hf_real_t)dts[(b0 >> 1) & 3U];
    if ((b1 & 3U) != 3U) {
        v.alloc_method = (hf_alloc_method_t)(b1 & 3U);
    }
    hf_controller_config_t cfg;
    if (hf_controller_config_default(&cfg, &v, dt) != HF_OK) {
        return 0;
    }
    const unsigned pm = (b0 >> 3) & 3U;
    cfg.pid_mode = pm == 1U ? HF_PID_CLASSIC : (pm == 2U ? HF_PID_PD : HF_PID_WINDOWED);
    cfg.feedforward = (b0 & 32U) == 0U;
    cfg.bias_feedforward = (b0 & 64U) != 0U;
    const bool init_ok = hf_controller_init(&g_ctl, &v, &cfg) == HF_OK;
    const uint32_t n = v.n_thrusters;
    const hf_thr_mask_t all = n >= 32U ? 0xffffffffU : ((1U << n) - 1U);

    double prev_speed[HF_MAX_THRUSTERS], prev_angle[HF_MAX_THRUSTERS];
    for (uint32_t i = 0; i < n; ++i) {
        prev_speed[i] = 0.0;
        prev_angle[i] = clampd(0.0, (double)v.thr[i].angle_min_rad, (double)v.thr[i].angle_max_rad);
    }
    hf_controller_input_t in;
    memset(&in, 0, sizeof(in));
    in.ready = all;
    for (unsigned tick = 0; tick < MAX_TICKS && !fz_empty(&f);) {
        const uint8_t op = fz_u8(&f);
        if ((op & 7U) == 5U) {
            const hf_real_t sp[HF_DOF] = {rr(&f, 300.0), rr(&f, 300.0), rr(&f, 4.0)};
            (void)hf_controller_set_point(&g_ctl, sp);
            continue;
        }
        if ((op & 7U) == 6U) {
            hf_waypoint_t wp[HF_GUID_MAX_WP + 1];
            const uint32_t k = (uint32_t)fz_u8(&f) % (HF_GUID_MAX_WP + 2U);
            for (uint32_t i = 0; i < k; ++i) {
                wp[i].x_m = rr(&f, 500.0);
                wp[i].y_m = rr(&f, 500.0);
                wp[i].psi_rad = rr(&f, 4.0);
                wp[i].z_m = rr(&f, 100.0);
                wp[i].speed_m_s = rr(&f, 4.0);
            }
            (void)hf_controller_set_track(&g_ctl, wp, k);
            continue;
        }
        if ((op & 7U) == 7U) {
            const uint8_t sub = fz_u8(&f) & 3U;
            if (sub == 0U) {
                hf_controller_reset(&g_ctl);
                for (uint32_t i = 0; i < n; ++i) {
                    prev_speed[i] = 0.0;
                    prev_angle[i] =
                        clampd(0.0, (double)v.thr[i].angle_min_rad, (double)v.thr[i].angle_max_rad);
                }
                continue;
            }
            if (sub == 1U) {
                (void)hf_controller_set_depth(&g_ctl, rr(&f, 200.0));
                continue;
            }
            /* else: tick again with the previous input (a steady state) */
        } else {
            memset(&in, 0, sizeof(in));
            in.ready = all;
            read_input(&f, n, &in);
        }
        ++tick;
        memset(&g_out, 0, sizeof(g_out));
        hf_controller_step(&g_ctl, &in, &g_out);
        const hf_controller_status_t *st = &g_out.st;
        for (uint32_t i = 0; i < n; ++i) {
            const hf_thr_cmd_t *c = &g_out.thr.cmd[i];
            const double sp = (double)c->speed_rps, an = (double)c->angle_rad;
            fz_check_cmd("hf_controller_step", i, &v.thr[i], (double)c->thrust_N, sp, an);
            const bool rdy = ((in.ready >> i) & 1U) != 0U;
            if ((!rdy || !init_ok) && (c->thrust_N != HF_R(0.0) || c->speed_rps != HF_R(0.0))) {
                FZ_FAIL("thruster %u not ready (or no configuration) but commanded %g N", i,
                        (double)c->thrust_N);
            }
            if (init_ok) {
                const double dn = (double)v.thr[i].speed_rate_rps_s * (double)dt;
                if (rdy && fabs(sp - prev_speed[i]) > dn * (1.0 + FZ_REL_TOL) + 1e-12) {
                    FZ_FAIL("thruster %u: speed step %.17g -> %.17g rev/s above the rate limit "
                            "%g rev/s per tick",
                            i, prev_speed[i], sp, dn);
                }
                if (v.thr[i].type == HF_THR_AZIMUTH || v.thr[i].type == HF_THR_MAIN_RUDDER) {
                    const double da = (double)v.thr[i].angle_rate_rad_s * (double)dt;
                    if (angle_step(&v.thr[i], prev_angle[i], an) > da * (1.0 + FZ_REL_TOL) + 1e-9) {
                        FZ_FAIL("thruster %u: angle step %.17g -> %.17g rad above the rate "
                                "limit %g rad per tick",
                                i, prev_angle[i], an, da);
                    }
                }
            }
            prev_speed[i] = sp;
            prev_angle[i] = an;
        }
        check_finite("f", g_out.f, HF_MAX_GEN);
        check_finite("tau_demand", st->tau_demand, HF_DOF);
        check_finite("tau_achieved", st->tau_achieved, HF_DOF);
        check_finite("f_i", st->f_i, HF_DOF);
        const hf_real_t depth[4] = {st->depth_est_m, st->depth_rate_m_s, st->heave_demand_N,
                                    st->heave_achieved_N};
        check_finite("depth loop", depth, 4U);
        if (st->ready) {
            check_finite("est.eta", st->est.eta, HF_DOF);
            check_finite("est.nu", st->est.nu, HF_DOF);
            check_finite("eta_cp", st->eta_cp, HF_DOF);
            check_finite("ref.eta_d", st->ref.eta_d, HF_DOF);
            check_finite("e_body", st->e_body, HF_DOF);
        }
    }
    return 0;
}
