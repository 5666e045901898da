/// @file fuzz_ctlapp.c
/// libFuzzer harness: the LCM input path of hf-controller (docs/fuzzing.md) - the bridge's
/// decode of every channel it subscribes (HF_MEAS, HF_THR_FB, HF_SETPOINT, HF_WAYPOINTS) into
/// hf_ctlapp_rx, and hf_ctlapp_tick, exactly as hf_controller_main.c calls them, without LCM.
///
/// The input picks a vessel (the shipped tanker or ROV) and real-time (fixed 0.5 s / 0.1 s
/// period) or lockstep (period learned), then a sequence of operations, each delivering one
/// message on one channel and optionally ticking:
///  - raw bytes (garbage, truncated, extended);
///  - a message of the channel's type with fuzzed fields (NaN / inf / huge values, any flags,
///    sequence numbers going backwards or jumping, wrong thruster counts, unknown modes, bad
///    waypoint counts), encoded with the generated LCM code;
///  - the same, then mutated bytes (the type fingerprint included), cut short or extended;
///  - a message of another channel's type (a wrong fingerprint on this channel).
/// After every tick: every command (HF_CMD) finite, thrust within the thruster's rating, rpm
/// within that rating's speed, angle within the thruster's range, n_thrusters the vessel's,
/// enabled_mask only the vessel's thrusters, and a thruster the last feedback reported FAILED or
/// POWER_LOST commanded zero. Sanitizer reports are crashes.
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_check.h"
#include "fuzz_input.h"
#include "hf_controller_app.h"

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define MAX_OPS   160U
#define BUF_BYTES 4096

static hf_vessel_t g_vessel[2];
static hf_ctlapp_t g_app; /* about 40 kB: static, as hf_controller_main.c keeps it */

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    fz_load_shipped_vessels("fuzz_ctlapp", g_vessel);
    return 0;
}

typedef struct {
    int64_t seq;
    int64_t period_us;
    uint32_t n_thr;
} gen_t;

static int enc_meas(fz_t *f, gen_t *g, uint8_t *buf)
{
    holdfast_measurement_t m;
    memset(&m, 0, sizeof(m));
    const uint8_t t = fz_u8(f);
    if (t < 224U) {
        g->seq += (int64_t)(int8_t)fz_u8(f); /* mostly forward, sometimes back or repeated */
    } else {
        g->seq = (int64_t)fz_u64(f);
    }
    m.seq = g->seq;
    m.sim_time_us = (int64_t)((uint64_t)g->seq * (uint64_t)g->period_us) + (int8_t)fz_u8(f);
    m.timestamp_us = (int64_t)fz_u32(f);
    m.valid = (int32_t)fz_u8(f);
    m.fresh = (int32_t)fz_u8(f);
    m.pos_ned_m[0] = fz_real(f, 400.0);
    m.pos_ned_m[1] = fz_real(f, 400.0);
    m.heading_rad = fz_real(f, 4.0);
    if ((m.valid & ~HOLDFAST_MEASUREMENT_T_VALID_POS & ~HOLDFAST_MEASUREMENT_T_VALID_HEADING) !=
        0) {
        m.vel_body_m_s[0] = fz_real(f, 5.0);
        m.vel_body_m_s[1] = fz_real(f, 5.0);
        m.yaw_rate_rad_s = fz_real(f, 1.0);
        m.depth_m = fz_real(f, 200.0);
        m.wind_speed_m_s = fz_real(f, 30.0);
        m.wind_from_body_rad = fz_real(f, 4.0);
    }
    return holdfast_measurement_t_encode(buf, 0, BUF_BYTES, &m);
}

static int enc_feedback(fz_t *f, const gen_t *g, uint8_t *buf)
{
    holdfast_thruster_feedback_t b;
    memset(&b, 0, sizeof(b));
    const uint8_t t = fz_u8(f);
    b.n_thrusters = t < 232U ? (int32_t)g->n_thr : (int32_t)(int8_t)fz_u8(f);
    b.sim_time_us = (int64_t)fz_u32(f);
    const uint8_t what = fz_u8(f);
    for (uint32_t i = 0; i < HOLDFAST_THRUSTER_FEEDBACK_T_MAX_THRUSTERS && i < g->n_thr; ++i) {
        b.fault_flags[i] = (what & 1U) != 0U ? (int32_t)fz_u8(f) : 0;
        if ((what & 2U) != 0U) {
            b.rpm[i] = fz_real(f, 300.0);
            b.angle_rad[i] = fz_real(f, 4.0);
            b.thrust_N[i] = fz_real(f, 1e6);
        }
    }
    return holdfast_thruster_feedback_t_encode(buf, 0, BUF_BYTES, &b);
}

static int enc_setpoint(fz_t *f, uint8_t *buf)
{
    holdfast_setpoint_t s;
    memset(&s, 0, sizeof(s));
    const uint8_t m = fz_u8(f);
    s.mode = m < 240U ? (int8_t)(m % 3U) : (int8_t)fz_u8(f);
    s.timestamp_us = (int64_t)fz_u32(f);
    s.pos_ned_m[0] = fz_real(f, 300.0);
    s.pos_ned_m[1] = fz_real(f, 300.0);
    s.heading_rad = fz_real(f, 4.0);
    s.depth_m = fz_real(f, 100.0);
    for (unsigned j = 0; j < 3U; ++j) {
        s.max_speed[j] = fz_real(f, 5.0);
    }
    return holdfast_setpoint_t_encode(buf, 0, BUF_BYTES, &s);
}

static int enc_waypoints(fz_t *f, uint8_t *buf)
{
    static holdfast_waypoints_t w;
    memset(&w, 0, sizeof(w));
    const uint8_t t = fz_u8(f);
    w.n_waypoints = t < 240U ? (int32_t)(1U + t % 32U) : (int32_t)(int8_t)fz_u8(f);
    w.start_index = (int32_t)(int8_t)fz_u8(f) % 34;
    w.accept_radius_m = fz_real(f, 10.0);
    for (int32_t i = 0; i < w.n_waypoints && i < HOLDFAST_WAYPOINTS_T_MAX_WAYPOINTS; ++i) {
        w.north_m[i] = fz_real(f, 500.0);
        w.east_m[i] = fz_real(f, 500.0);
        w.heading_rad[i] = fz_real(f, 4.0);
        w.depth_m[i] = fz_real(f, 100.0);
        w.speed_m_s[i] = fz_real(f, 4.0);
    }
    return holdfast_waypoints_t_encode(buf, 0, BUF_BYTES, &w);
}

static size_t make_message(fz_t *f, gen_t *g, uint8_t op, hf_bridge_rx_t chan, uint8_t *buf)
{
    const unsigned kind = (op >> 2) & 3U;
    if (kind == 0U) { /* raw bytes */
        const size_t want = (size_t)fz_u16(f) % BUF_BYTES;
        const uint8_t *p;
        const size_t k = fz_bytes(f, want, &p);
        memcpy(buf, p, k);
        return k;
    }
    /* kind 3: another channel's type on this channel */
    const unsigned type = kind == 3U ? (unsigned)fz_u8(f) & 3U : (unsigned)chan;
    int len = -1;
    switch (type) {
    case 0U:
        len = enc_meas(f, g, buf);
        break;
    case 1U:
        len = enc_feedback(f, g, buf);
        break;
    case 2U:
        len = enc_setpoint(f, buf);
        break;
    default:
        len = enc_waypoints(f, buf);
        break;
    }
    if (len < 0) {
        abort(); /* the encode buffer is large enough for every type */
    }
    size_t n = (size_t)len;
    if (kind == 2U) { /* mutate: flip bytes, then cut short or extend */
        const unsigned flips = fz_u8(f) & 7U;
        for (unsigned k = 0; k < flips && n > 0U; ++k) {
            const size_t at = (size_t)fz_u16(f) % n;
            buf[at] ^= fz_u8(f);
        }
        const int delta = (int)(int8_t)fz_u8(f);
        if (delta < 0 && (size_t)(-delta) <= n) {
            n -= (size_t)(-delta);
        } else if (delta > 0) {
            for (int k = 0; k < delta; ++k) {
                buf[n++] = fz_u8(f);
            }
        }
    }
    return n;
}

static void check_cmd(const hf_ctlapp_t *a, const holdfast_thruster_command_t *cmd)
{
    const hf_vessel_t *v = &a->vessel;
    if (cmd->n_thrusters != (int32_t)v->n_thrusters) {
        FZ_FAIL("HF_CMD: n_thrusters %d, the vessel has %u", cmd->n_thrusters, v->n_thrusters);
    }
    const uint32_t all = v->n_thrusters >= 32U ? 0xffffffffU : ((1U << v->n_thrusters) - 1U);
    if (((uint32_t)cmd->enabled_mask & ~all) != 0U) {
        FZ_FAIL("HF_CMD: enabled_mask 0x%x beyond the vessel's thrusters",
                (unsigned)cmd->enabled_mask);
    }
    for (uint32_t i = 0; i < HOLDFAST_THRUSTER_COMMAND_T_MAX_THRUSTERS; ++i) {
        if (i >= v->n_thrusters) {
            if (cmd->thrust_N[i] != 0.0 || cmd->rpm[i] != 0.0 || cmd->angle_rad[i] != 0.0) {
                FZ_FAIL("HF_CMD: entry %u beyond the vessel's thrusters not zero", i);
            }
            continue;
        }
        fz_check_cmd("HF_CMD", i, &v->thr[i], cmd->thrust_N[i], cmd->rpm[i] / 60.0,
                     cmd->angle_rad[i]);
        const int32_t dead = HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_FAILED |
                             HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_POWER_LOST;
        if (a->have_fb && (a->fb.fault_flags[i] & dead) != 0 &&
            (cmd->thrust_N[i] != 0.0 || cmd->rpm[i] != 0.0 ||
             ((uint32_t)cmd->enabled_mask >> i & 1U) != 0U)) {
            FZ_FAIL("HF_CMD: thruster %u reported failed / power lost but commanded %g N", i,
                    cmd->thrust_N[i]);
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_t f = fz_make(data, size);
    const uint8_t b0 = fz_u8(&f);
    const hf_vessel_t *v = &g_vessel[b0 & 1U];
    static const double dts[4] = {0.0, 0.5, 0.1, 0.0}; /* 0: lockstep, learn the period */
    const double dt = dts[(b0 >> 1) & 3U];
    if (hf_ctlapp_init(&g_app, v, (hf_real_t)dt) != HF_OK) {
        abort(); /* the shipped vessels initialise */
    }
    gen_t g = {0, (b0 & 8U) != 0U ? 100000 : 500000, v->n_thrusters};
    hf_ctlapp_tick_in_t ti;
    memset(&ti, 0, sizeof(ti));
    ti.lockstep = dt == 0.0;
    ti.now_us = 1700000000000000;
    static uint8_t buf[2 * BUF_BYTES];
    holdfast_thruster_command_t cmd;
    holdfast_controller_status_t st;
    for (unsigned k = 0; k < MAX_OPS && !fz_empty(&f); ++k) {
        const uint8_t op = fz_u8(&f);
        if (op < 0xF0U) {
            const hf_bridge_rx_t chan = (hf_bridge_rx_t)(op & 3U);
            const size_t n = make_message(&f, &g, op, chan, buf);
            /* the transport hands over what LCM received, zero bytes included */
            hf_ctlapp_rx(&g_app, chan, buf, n);
            if ((op & 0x10U) == 0U) {
                continue;
            }
        }
        ti.now_us += 100000;
        hf_ctlapp_tick(&g_app, &ti, &cmd, &st);
        check_cmd(&g_app, &cmd);
        hf_ctlapp_stop_cmd(&g_app, ti.now_us, &cmd);
        check_cmd(&g_app, &cmd);
    }
    return 0;
}
