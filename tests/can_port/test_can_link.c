// firmware/port/hf_can_link.c on the fake SocketCAN, with the controller app
// (firmware/app/hf_controller_app.c) receiving its feedback as hf-controller --can does: the
// command frames decode with the codec to the tick's command, a drive that reports a fault or
// goes silent beyond the timeout is left out of the allocation in that tick (zero thrust), a
// frame with a bad CRC or a replayed counter is refused, and the loop goes on through a full
// queue, error frames and an interface that goes down and comes back.
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include <linux/can.h>
#include <linux/can/error.h>

#include "fake_can_ops.h"
#include "hf_can_link.h"
#include "hf_controller_app.h"
#include "hf_vessel_load.h"
#include "test_msgs.h"

#define N_THR      6u
#define PERIOD_US  500000 /* the tanker's 2 Hz */
#define TIMEOUT_US 1200000

static fake_can_t g_f;
static hf_can_ops_t g_ops;
static hf_can_link_t g_link;
static hf_vessel_t g_tanker;
static hf_ctlapp_t g_app;
static holdfast_thruster_command_t g_cmd;
static holdfast_controller_status_t g_st;
static uint8_t g_buf[TM_BUF];
static uint8_t g_fb_counter[N_THR], g_st_counter[N_THR];
static int64_t g_seq;

static hf_can_link_config_t cfg(void)
{
    hf_can_link_config_t c = hf_can_link_default_config("vcan0", N_THR);
    c.timeout_us = TIMEOUT_US;
    return c;
}

static int setup(void **state)
{
    (void)state;
    fake_can_init(&g_f, "vcan0");
    g_ops = fake_can_ops(&g_f);
    char err[512];
    if (hf_vessel_load(HF_SOURCE_DIR "/config/vessels/shuttle_tanker.toml", &g_tanker, err,
                       sizeof err) != HF_PORT_OK) {
        fprintf(stderr, "%s\n", err);
        return -1;
    }
    if (hf_ctlapp_init(&g_app, &g_tanker, (hf_real_t)(PERIOD_US * 1e-6)) != HF_OK) {
        return -1;
    }
    memset(g_fb_counter, 0, sizeof g_fb_counter);
    memset(g_st_counter, 0, sizeof g_st_counter);
    g_seq = 0;
    hf_can_link_config_t c = cfg();
    return hf_can_link_open(&g_link, &c, &g_ops) == HF_CAN_SOCK_OK ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    hf_can_link_close(&g_link);
    return fake_can_open_fds(&g_f) == 0u ? 0 : -1;
}

static float clampf(double v, double lim)
{
    return (float)(v > lim ? lim : v < -lim ? -lim : v);
}

/// Drive i's feedback frame (next counter), as a drive that follows the last command would
/// send it (the app compares feedback with its commands).
static hf_can_frame_t fb_frame(uint32_t i, uint8_t faults)
{
    hf_can_thr_fb_t fb;
    memset(&fb, 0, sizeof fb);
    fb.thruster = (uint8_t)i;
    fb.thrust_N = clampf(g_cmd.thrust_N[i], 2e6);
    fb.speed_rps = clampf(g_cmd.rpm[i] / 60.0, 66.0);
    fb.angle_rad = clampf(g_cmd.angle_rad[i], 3.14);
    fb.faults = faults;
    fb.counter = g_fb_counter[i];
    g_fb_counter[i] = hf_can_counter_next(g_fb_counter[i]);
    hf_can_frame_t f;
    assert_int_equal(hf_can_pack_thr_fb(&fb, &f), HF_CAN_OK);
    return f;
}

static hf_can_frame_t status_frame(uint32_t i, uint8_t state)
{
    hf_can_drv_status_t s;
    memset(&s, 0, sizeof s);
    s.thruster = (uint8_t)i;
    s.state = state;
    s.dc_link_V = 690.0f;
    s.motor_temp_degC = 40.0f;
    s.counter = g_st_counter[i];
    g_st_counter[i] = hf_can_counter_next(g_st_counter[i]);
    hf_can_frame_t f;
    assert_int_equal(hf_can_pack_drv_status(&s, &f), HF_CAN_OK);
    return f;
}

/// Every drive in `answering` sends feedback with faults[i] (NULL: none).
static void drives_answer(uint32_t answering, const uint8_t *faults)
{
    for (uint32_t i = 0; i < N_THR; ++i) {
        if ((answering & (1u << i)) != 0u) {
            hf_can_frame_t f = fb_frame(i, faults != NULL ? faults[i] : 0u);
            fake_can_push_frame(&g_f, &f);
        }
    }
}

/// One hf-controller --can tick at tick clock now: a measurement 30 m south of the DP target
/// (thrust wanted), CAN poll, feedback to the app, the app's tick, commands to CAN.
static void tick(int64_t now_us)
{
    ++g_seq;
    const int n = tm_meas(g_buf, g_seq, PERIOD_US, -30.0, 0.0, 0.0, NAN, TM_VALID_PH, TM_VALID_PH);
    hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_MEAS, g_buf, (size_t)n);
    (void)hf_can_link_poll(&g_link, now_us);
    assert_true(hf_can_link_deliver(&g_link, now_us, 1, hf_ctlapp_rx, &g_app) >= 0);
    hf_ctlapp_tick_in_t ti;
    memset(&ti, 0, sizeof ti);
    ti.now_us = 1700000000000000LL + now_us;
    hf_ctlapp_tick(&g_app, &ti, &g_cmd, &g_st);
    (void)hf_can_link_send(&g_link, &g_cmd, (uint32_t)g_st.available_mask, now_us, ti.now_us);
}

static void enter_dp(void)
{
    const int n = tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 0.0, 0.0, 0.0, NAN);
    hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_SETPOINT, g_buf, (size_t)n);
}

static double abs_thrust(uint32_t i)
{
    return fabs(g_cmd.thrust_N[i]);
}

/* ---- commands ------------------------------------------------------------------------------ */

static uint32_t g_rng = 0x2545F491u;
static uint32_t rnd(void)
{
    g_rng ^= g_rng << 13;
    g_rng ^= g_rng >> 17;
    g_rng ^= g_rng << 5;
    return g_rng;
}
static double uni(double lo, double hi)
{
    return lo + (hi - lo) * (double)rnd() / 4294967295.0; /* off the wire's grid */
}

static void test_can_link__command_frames_decode_to_exactly_the_commands_values(void **state)
{
    (void)state;
    uint8_t expect_counter[N_THR] = {0};
    uint8_t expect_hb = 0;
    uint32_t n_speed = 0, n_thrust = 0, n_hold = 0, n_hb = 0;
    double worst_rpm = 0.0, worst_N = 0.0, worst_rad = 0.0;
    for (int k = 0; k < 400; ++k) {
        holdfast_thruster_command_t c;
        memset(&c, 0, sizeof c);
        c.n_thrusters = (int32_t)N_THR;
        c.mode = (int8_t)(rnd() % 4u);
        c.enabled_mask = (int32_t)(rnd() & 0x3Fu);
        for (uint32_t i = 0; i < N_THR; ++i) {
            c.thrust_N[i] = uni(-1.9e6, 1.9e6);
            c.rpm[i] = (rnd() % 3u) == 0u ? (double)NAN : uni(-3900.0, 3900.0);
            c.angle_rad[i] = (rnd() % 5u) == 0u ? (double)NAN : uni(-3.14159, 3.14159);
        }
        const uint32_t first = g_f.n_log;
        const int64_t now = (int64_t)k * 50000; /* 20 Hz: a heartbeat every second tick */
        const uint32_t avail = rnd() & 0x3Fu;
        const uint32_t sent = hf_can_link_send(&g_link, &c, avail, now, 1);
        const bool hb = (k % 2) == 0;
        assert_int_equal(sent, N_THR + (hb ? 1u : 0u));
        assert_int_equal(g_f.n_log - first, sent);
        uint32_t j = first;
        if (hb) {
            hf_can_frame_t f = {g_f.log[j].can_id, g_f.log[j].can_dlc, {0}};
            memcpy(f.data, g_f.log[j].data, 8);
            hf_can_heartbeat_t h;
            assert_int_equal(hf_can_unpack_heartbeat(&f, &h), HF_CAN_OK);
            assert_int_equal(h.enabled_mask, (uint32_t)c.enabled_mask);
            assert_int_equal(h.available_mask, avail);
            assert_int_equal(h.n_thrusters, N_THR);
            assert_int_equal(h.ctrl_mode, (uint8_t)c.mode);
            assert_int_equal(h.health, avail == 0x3Fu ? HF_CAN_HEALTH_OK
                                       : avail != 0u  ? HF_CAN_HEALTH_DEGRADED
                                                      : HF_CAN_HEALTH_FAULT);
            assert_int_equal(h.counter, expect_hb);
            expect_hb = hf_can_counter_next(expect_hb);
            ++j;
            ++n_hb;
        }
        for (uint32_t i = 0; i < N_THR; ++i, ++j) {
            hf_can_frame_t f = {g_f.log[j].can_id, g_f.log[j].can_dlc, {0}};
            memcpy(f.data, g_f.log[j].data, 8);
            assert_int_equal(f.id, HF_CAN_ID_THR_CMD + i);
            hf_can_thr_cmd_t d;
            assert_int_equal(hf_can_unpack_thr_cmd(&f, &d), HF_CAN_OK); /* CRC, ranges */
            assert_int_equal(d.thruster, i);
            assert_int_equal(d.counter, expect_counter[i]);
            expect_counter[i] = hf_can_counter_next(expect_counter[i]);
            assert_int_equal(d.enable, ((uint32_t)c.enabled_mask >> i) & 1u);
            assert_int_equal(d.ctrl_mode, (uint8_t)c.mode);
            if (isnan(c.rpm[i])) {
                assert_int_equal(d.sp_mode, HF_CAN_SP_THRUST);
                assert_true(isnan(d.speed_rps));
                const double e = fabs((double)d.thrust_N - c.thrust_N[i]);
                worst_N = e > worst_N ? e : worst_N;
                assert_true(e <= 0.125 + 0.125); /* half a 0.25 N step + float rounding */
                ++n_thrust;
            } else {
                assert_int_equal(d.sp_mode, HF_CAN_SP_SPEED);
                assert_true(isnan(d.thrust_N));
                const double e = fabs(60.0 * (double)d.speed_rps - c.rpm[i]);
                worst_rpm = e > worst_rpm ? e : worst_rpm;
                assert_true(e <= 0.0005 + 1e-6 * fabs(c.rpm[i])); /* half a 0.001 rpm step */
                ++n_speed;
            }
            if (isnan(c.angle_rad[i])) {
                assert_true(isnan(d.angle_rad)); /* Invalid: hold */
                ++n_hold;
            } else {
                const double e = fabs((double)d.angle_rad - c.angle_rad[i]);
                worst_rad = e > worst_rad ? e : worst_rad;
                assert_true(e <= 0.5e-4 + 1e-6);
            }
        }
    }
    assert_int_equal(g_link.count.tx_cmd, 400u * N_THR);
    assert_int_equal(g_link.count.tx_heartbeat, 200);
    assert_int_equal(g_link.count.tx_invalid, 0);
    printf("command frames: %u speed, %u thrust, %u angle hold, %u heartbeats; worst error "
           "%.2g rpm, %.3g N, %.2g rad\n",
           n_speed, n_thrust, n_hold, n_hb, worst_rpm, worst_N, worst_rad);
}

static void test_can_link__a_value_the_wire_cannot_carry_is_sent_invalid(void **state)
{
    (void)state;
    holdfast_thruster_command_t c;
    memset(&c, 0, sizeof c);
    c.n_thrusters = (int32_t)N_THR;
    c.mode = 1;
    c.enabled_mask = 0x3F;
    c.rpm[0] = 5000.0; /* beyond +-4000 rpm */
    c.rpm[1] = INFINITY;
    c.thrust_N[1] = 3e6; /* beyond +-2e6 N */
    c.rpm[2] = NAN;
    c.thrust_N[2] = NAN;
    c.mode = 9; /* unknown: IDLE */
    assert_int_equal(hf_can_link_send(&g_link, &c, 0x3Fu, 0, 1), N_THR + 1u);
    assert_int_equal(g_link.count.tx_invalid, 2);
    for (uint32_t i = 0; i < 3u; ++i) {
        hf_can_frame_t f = {g_f.log[1u + i].can_id, 8u, {0}};
        memcpy(f.data, g_f.log[1u + i].data, 8);
        hf_can_thr_cmd_t d;
        assert_int_equal(hf_can_unpack_thr_cmd(&f, &d), HF_CAN_OK);
        assert_true(isnan(d.thrust_N) && isnan(d.speed_rps)); /* Invalid: the drive stops */
        assert_int_equal(d.ctrl_mode, HF_CAN_MODE_IDLE);
    }
}

/* ---- feedback into the app ------------------------------------------------------------------ */

static void test_can_link__a_drive_reporting_a_fault_is_allocated_away_in_that_tick(void **state)
{
    (void)state;
    enter_dp();
    int64_t t = 0;
    for (int k = 0; k < 6; ++k, t += PERIOD_US) {
        drives_answer(0x3Fu, NULL);
        tick(t);
    }
    assert_int_equal(g_app.ready, 0x3F);
    assert_true(abs_thrust(2) > 0.0 || abs_thrust(3) > 0.0);
    /* drive 2 FAILED, drive 4 POWER_LOST, drive 1 only SATURATED: 2 and 4 out in this tick */
    const uint8_t faults[N_THR] = {0, HF_CAN_FAULT_SATURATED,  HF_CAN_FAULT_FAILED,
                                   0, HF_CAN_FAULT_POWER_LOST, 0};
    drives_answer(0x3Fu, faults);
    tick(t);
    t += PERIOD_US;
    assert_int_equal(g_app.ready, 0x3F & ~(1 << 2) & ~(1 << 4));
    assert_true(abs_thrust(2) == 0.0 && g_cmd.rpm[2] == 0.0);
    assert_true(abs_thrust(4) == 0.0 && g_cmd.rpm[4] == 0.0);
    assert_int_equal(g_link.count.drive_faults, 2);
    assert_int_equal(g_link.fb_msg.fault_flags[1], HF_CAN_FAULT_SATURATED);
    /* the same through the drive status: tripped, then ready again */
    drives_answer(0x3Fu, NULL);
    hf_can_frame_t s = status_frame(3u, HF_CAN_DRV_TRIPPED);
    fake_can_push_frame(&g_f, &s);
    tick(t);
    t += PERIOD_US;
    assert_int_equal(g_app.ready, 0x3F & ~(1 << 3));
    assert_true(abs_thrust(3) == 0.0);
    drives_answer(0x3Fu, NULL);
    s = status_frame(3u, HF_CAN_DRV_RUNNING);
    fake_can_push_frame(&g_f, &s);
    tick(t);
    assert_int_equal(g_app.ready, 0x3F);
    assert_int_equal(g_link.count.rx_status, 2);
    /* the feedback values reach the app's message: rpm = 60 speed_rps (0.5 rpm steps) */
    const hf_can_frame_t echo = fb_frame(5u, 0u);
    fake_can_push_frame(&g_f, &echo);
    hf_can_thr_fb_t sent;
    assert_int_equal(hf_can_unpack_thr_fb(&echo, &sent), HF_CAN_OK);
    tick(t + PERIOD_US);
    assert_true(fabs(g_link.fb_msg.rpm[5] - 60.0 * (double)sent.speed_rps) < 1e-3);
    assert_true(fabs(g_link.fb_msg.thrust_N[5] - (double)sent.thrust_N) < 1e-3);
    assert_true(fabs(g_link.fb_msg.angle_rad[5] - (double)sent.angle_rad) < 1e-6);
}

static void
test_can_link__a_silent_drive_is_not_ready_after_the_timeout_and_back_when_heard(void **state)
{
    (void)state;
    enter_dp();
    int64_t t = 0;
    for (int k = 0; k < 4; ++k, t += PERIOD_US) {
        drives_answer(0x3Fu, NULL);
        tick(t);
    }
    const int64_t last_heard = t - PERIOD_US;
    /* drive 5 stops answering; TIMEOUT_US = 2.4 periods: ready while silence <= timeout */
    int ticks_ready = 0;
    while (t - last_heard <= TIMEOUT_US) {
        drives_answer(0x1Fu, NULL);
        tick(t);
        assert_int_equal(g_app.ready, 0x3F);
        assert_true((g_link.fb_msg.fault_flags[5] & HF_CAN_FAULT_FAILED) == 0);
        ++ticks_ready;
        t += PERIOD_US;
    }
    assert_int_equal(ticks_ready, 2);
    drives_answer(0x1Fu, NULL);
    tick(t);
    t += PERIOD_US;
    assert_int_equal(g_app.ready, 0x1F);
    assert_true(abs_thrust(5) == 0.0 && g_cmd.rpm[5] == 0.0);
    assert_int_equal(g_link.fb_msg.fault_flags[5],
                     HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_FAILED |
                         HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_FEEDBACK_LOST);
    assert_int_equal(g_link.count.drive_timeouts, 1);
    /* it comes back with its counter far ahead: after the silence its first frame
       re-synchronises the sequence (AUTOSAR E2E after a timeout) and is accepted: ready again
       in that very tick */
    g_fb_counter[5] = (uint8_t)((g_fb_counter[5] + 9u) % 16u);
    drives_answer(0x3Fu, NULL);
    tick(t);
    t += PERIOD_US;
    assert_int_equal(g_app.ready, 0x3F);
    assert_int_equal(g_link.count.rx_bad_counter, 0);
    assert_int_equal(g_link.count.rx_resync, 1);
    drives_answer(0x3Fu, NULL);
    tick(t);
    assert_int_equal(g_app.ready, 0x3F);
    assert_int_equal(g_link.count.rx_bad_counter, 0);
    assert_int_equal(g_link.count.rx_resync, 1);
    assert_int_equal(g_link.count.drive_timeouts, 1);
}

static void
test_can_link__after_a_timeout_the_first_frame_with_a_good_crc_resyncs_the_counter(void **state)
{
    (void)state;
    enter_dp();
    int64_t t = 0;
    for (int k = 0; k < 3; ++k, t += PERIOD_US) {
        drives_answer(0x3Fu, NULL);
        hf_can_frame_t s = status_frame(4u, HF_CAN_DRV_RUNNING);
        fake_can_push_frame(&g_f, &s);
        tick(t);
    }
    assert_int_equal(g_app.ready, 0x3F);
    /* within the timeout a counter jump is refused as before (no resync) */
    g_fb_counter[3] = (uint8_t)((g_fb_counter[3] + 7u) % 16u);
    drives_answer(0x3Fu, NULL);
    tick(t);
    t += PERIOD_US;
    assert_int_equal(g_link.count.rx_bad_counter, 1);
    assert_int_equal(g_link.count.rx_resync, 0);
    /* drive 4 falls silent (feedback and status) beyond the timeout */
    const uint8_t last_fb = (uint8_t)((g_fb_counter[4] + 15u) % 16u);
    const uint8_t last_st = (uint8_t)((g_st_counter[4] + 15u) % 16u);
    const int64_t heard = t - PERIOD_US;
    while (t - heard <= TIMEOUT_US) {
        drives_answer(0x2Fu, NULL);
        tick(t);
        t += PERIOD_US;
    }
    drives_answer(0x2Fu, NULL);
    tick(t);
    t += PERIOD_US;
    assert_int_equal(g_app.ready, 0x2F);
    assert_int_equal(g_link.count.drive_timeouts, 1);
    /* after the silence: a frame with a bad CRC does not resynchronise (refused for its CRC) */
    g_fb_counter[4] = (uint8_t)((g_fb_counter[4] + 5u) % 16u);
    hf_can_frame_t bad = fb_frame(4u, 0u);
    bad.data[HF_CAN_CRC_BYTE] ^= 0x80u;
    fake_can_push_frame(&g_f, &bad);
    /* a replay of its last accepted frame (the same Counter): still refused, a repeat */
    g_fb_counter[4] = last_fb;
    hf_can_frame_t replay = fb_frame(4u, 0u);
    fake_can_push_frame(&g_f, &replay);
    drives_answer(0x2Fu, NULL);
    tick(t);
    t += PERIOD_US;
    assert_int_equal(g_link.count.rx_bad_crc, 1);
    assert_int_equal(g_link.count.rx_bad_counter, 2);
    assert_int_equal(g_link.count.rx_resync, 0);
    assert_int_equal(g_app.ready, 0x2F);
    /* the drive back, its counters moved on by 11 (feedback) and 6 (status): the first frame
       of each identifier is accepted as the new reference, the drive ready in that tick */
    g_fb_counter[4] = (uint8_t)((last_fb + 11u) % 16u);
    g_st_counter[4] = (uint8_t)((last_st + 6u) % 16u);
    const uint32_t fb0 = g_link.count.rx_fb, st0 = g_link.count.rx_status;
    drives_answer(0x3Fu, NULL);
    hf_can_frame_t s = status_frame(4u, HF_CAN_DRV_RUNNING);
    fake_can_push_frame(&g_f, &s);
    tick(t);
    t += PERIOD_US;
    assert_int_equal(g_link.count.rx_fb, fb0 + 6u);
    assert_int_equal(g_link.count.rx_status, st0 + 1u);
    assert_int_equal(g_link.count.rx_resync, 2);
    assert_int_equal(g_link.count.rx_bad_counter, 2);
    assert_int_equal(g_app.ready, 0x3F);
    /* and the sequence goes on from it: +1 accepted, a jump (no silence now) refused */
    drives_answer(0x3Fu, NULL);
    tick(t);
    t += PERIOD_US;
    assert_int_equal(g_link.count.rx_fb, fb0 + 12u);
    g_fb_counter[4] = (uint8_t)((g_fb_counter[4] + 8u) % 16u);
    drives_answer(0x10u, NULL);
    tick(t);
    assert_int_equal(g_link.count.rx_bad_counter, 3);
    assert_int_equal(g_link.count.rx_resync, 2);
}

static void
test_can_link__a_drive_never_heard_is_not_ready_once_the_timeout_has_passed(void **state)
{
    (void)state;
    int64_t t = 1000000; /* the tick clock need not start at 0 */
    tick(t);
    assert_int_equal(g_app.ready, 0x3F); /* nothing heard yet: allocated, angles not used */
    assert_int_equal(g_link.fb_msg.fault_flags[0],
                     HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_FEEDBACK_LOST);
    /* delivered once; a tick with no news delivers nothing (the app ages its feedback) */
    assert_int_equal(g_link.count.delivered, 1);
    tick(t + PERIOD_US);
    assert_int_equal(g_link.count.delivered, 1);
    assert_int_equal(g_app.count.rx[HF_BRIDGE_RX_FEEDBACK], 1);
    t += TIMEOUT_US;
    drives_answer(0x3Eu, NULL); /* all but drive 0 */
    tick(t);
    assert_int_equal(g_app.ready, 0x3F);
    t += PERIOD_US;
    drives_answer(0x3Eu, NULL);
    tick(t);
    assert_int_equal(g_app.ready, 0x3E);
    assert_int_equal(g_link.count.delivered, 3);
    assert_int_equal(g_app.count.rx[HF_BRIDGE_RX_FEEDBACK], 3);
    /* a new run (the tick clock steps back, lockstep): every silence clock restarts */
    tick(0);
    assert_int_equal(g_app.ready, 0x3F);
}

static void test_can_link__bad_crc_and_replayed_counter_are_refused(void **state)
{
    (void)state;
    int64_t t = 0;
    drives_answer(0x3Fu, NULL);
    tick(t);
    t += PERIOD_US;
    assert_int_equal(g_link.count.rx_fb, N_THR);
    /* a FAILED report with a wrong CRC: refused, the drive stays ready */
    hf_can_frame_t bad = fb_frame(1u, HF_CAN_FAULT_FAILED);
    bad.data[HF_CAN_CRC_BYTE] ^= 0x01u;
    fake_can_push_frame(&g_f, &bad);
    /* a payload bit flipped under the old CRC: refused */
    hf_can_frame_t flip = fb_frame(2u, HF_CAN_FAULT_FAILED);
    flip.data[0] ^= 0x10u;
    fake_can_push_frame(&g_f, &flip);
    tick(t);
    t += PERIOD_US;
    assert_int_equal(g_link.count.rx_bad_crc, 2);
    assert_int_equal(g_app.ready, 0x3F);
    assert_int_equal(g_link.fb_msg.fault_flags[1], 0);
    /* drive 0 goes quiet but its last frame is replayed every tick: refused, it times out */
    hf_can_frame_t last = fb_frame(0u, 0u);
    fake_can_push_frame(&g_f, &last);
    tick(t);
    t += PERIOD_US;
    const uint32_t ok_before = g_link.count.rx_fb;
    int k = 0;
    for (; k < 6; ++k, t += PERIOD_US) {
        drives_answer(0x3Eu, NULL); /* the others answer */
        fake_can_push_frame(&g_f, &last);
        tick(t);
    }
    assert_int_equal(g_link.count.rx_fb, ok_before + 6u * 5u);
    assert_int_equal(g_link.count.rx_bad_counter, 6);
    assert_int_equal(g_app.ready, 0x3E); /* the replays did not keep it alive */
    assert_int_equal(g_link.count.drive_timeouts, 1);
    /* a frame for another kind / beyond the vessel's thrusters is ignored */
    hf_can_frame_t other = fb_frame(0u, 0u);
    other.id = HF_CAN_ID_THR_FB + 7u;
    hf_can_link_rx_frame(&g_link, &other, -1, t);
    assert_int_equal(g_link.count.rx_other, 1);
    /* a short frame is a bad frame */
    hf_can_frame_t shortf = fb_frame(3u, 0u);
    shortf.len = 7u;
    hf_can_link_rx_frame(&g_link, &shortf, -1, t);
    assert_int_equal(g_link.count.rx_bad_frame, 1);
}

/* ---- the loop goes on ----------------------------------------------------------------------- */

static void test_can_link__a_full_queue_drops_frames_counted_and_the_next_tick_sends(void **state)
{
    (void)state;
    for (uint32_t k = 0; k < N_THR + 1u; ++k) {
        fake_can_script(&g_f, -ENOBUFS);
    }
    drives_answer(0x3Fu, NULL);
    tick(0);
    assert_int_equal(g_f.n_log, 0);
    assert_int_equal(g_link.count.tx_failed, N_THR + 1u);
    assert_int_equal(g_link.tx.counters.tx_dropped, N_THR + 1u);
    drives_answer(0x3Fu, NULL);
    tick(PERIOD_US);
    assert_int_equal(g_f.n_log, N_THR + 1u); /* heartbeat (0.5 s later) and the six */
    /* the drive sees the lost frame as a counter step of 2 (docs/can.md: lost frames) */
    hf_can_frame_t f = {g_f.log[1].can_id, 8u, {0}};
    memcpy(f.data, g_f.log[1].data, 8);
    hf_can_thr_cmd_t d;
    assert_int_equal(hf_can_unpack_thr_cmd(&f, &d), HF_CAN_OK);
    assert_int_equal(d.counter, 1);
    assert_int_equal(g_app.ready, 0x3F);
}

static void
test_can_link__error_frames_and_bus_off_are_counted_and_feedback_still_read(void **state)
{
    (void)state;
    uint8_t d[8] = {0};
    fake_can_push(&g_f, CAN_ERR_FLAG | CAN_ERR_BUSOFF, 8u, d);
    d[1] = CAN_ERR_CRTL_RX_PASSIVE;
    fake_can_push(&g_f, CAN_ERR_FLAG | CAN_ERR_CRTL, 8u, d);
    drives_answer(0x3Fu, NULL);
    tick(0);
    assert_int_equal(g_link.rx.counters.err_frames, 2);
    assert_int_equal(g_link.rx.counters.err_bus_off, 1);
    assert_int_equal(g_link.rx.counters.err_passive, 1);
    assert_int_equal(g_link.count.rx_fb, N_THR);
    assert_false(g_link.rx.bus_off); /* data frames came after it */
}

static void test_can_link__interface_down_and_back_drives_time_out_then_recover(void **state)
{
    (void)state;
    enter_dp();
    int64_t t = 0;
    for (int k = 0; k < 3; ++k, t += PERIOD_US) {
        drives_answer(0x3Fu, NULL);
        tick(t);
    }
    fake_can_set_up(&g_f, false);
    const uint32_t logged = g_f.n_log;
    for (int k = 0; k < 6; ++k, t += PERIOD_US) {
        tick(t); /* nothing on the bus */
    }
    assert_int_equal(g_f.n_log, logged);
    assert_true(g_link.tx.counters.down >= 1u && g_link.rx.counters.down >= 1u);
    assert_true(g_link.tx.counters.tx_down >= 6u * N_THR);
    assert_int_equal(g_app.ready, 0); /* every drive silent beyond the timeout */
    assert_int_equal(g_link.count.drive_timeouts, N_THR);
    for (uint32_t i = 0; i < N_THR; ++i) {
        assert_true(abs_thrust(i) == 0.0);
    }
    fake_can_set_up(&g_f, true);
    /* reopened within retry_us (1 s = 2 ticks); the drives answer again */
    for (int k = 0; k < 3; ++k, t += PERIOD_US) {
        drives_answer(0x3Fu, NULL);
        tick(t);
    }
    assert_true(g_link.tx.up && g_link.rx.up);
    assert_true(g_link.tx.counters.reopens >= 1u && g_link.rx.counters.reopens >= 1u);
    assert_true(g_f.n_log > logged);
    assert_int_equal(g_app.ready, 0x3F);
    printf("interface down 3 s: tx down %u, rx down %u, reopens %u+%u (failed %u+%u), frames "
           "not sent %u\n",
           g_link.tx.counters.down, g_link.rx.counters.down, g_link.tx.counters.reopens,
           g_link.rx.counters.reopens, g_link.tx.counters.reopen_fails,
           g_link.rx.counters.reopen_fails, g_link.tx.counters.tx_down);
}

static void test_can_link__latency_from_the_own_frames_socket_timestamps(void **state)
{
    (void)state;
    hf_can_link_close(&g_link);
    hf_can_link_config_t c = cfg();
    c.latency = true;
    assert_int_equal(hf_can_link_open(&g_link, &c, &g_ops), HF_CAN_SOCK_OK);
    assert_true(g_link.rx.timestamps);
    const fake_fd_t *fd = &g_f.fd[g_link.rx.fd - 100];
    assert_int_equal(fd->n_filters, 3u * N_THR); /* feedback, status and own commands */
    const int64_t wall = 1700000000000000LL;
    holdfast_thruster_command_t cmd;
    memset(&cmd, 0, sizeof cmd);
    cmd.n_thrusters = (int32_t)N_THR;
    assert_int_equal(hf_can_link_send(&g_link, &cmd, 0x3Fu, 0, wall), N_THR + 1u);
    /* the kernel loops the commands back to the feedback socket, stamped 250 us later */
    g_f.rx_time_ns = (wall + 250) * 1000;
    for (uint32_t j = 0; j < g_f.n_log; ++j) {
        fake_can_push(&g_f, g_f.log[j].can_id, 8u, g_f.log[j].data);
    }
    (void)hf_can_link_poll(&g_link, 1);
    assert_int_equal(g_link.count.rx_own, N_THR);
    assert_int_equal(g_link.latency.n, N_THR);
    assert_int_equal(hf_rt_hist_quantile_us(&g_link.latency, 0.5), 250);
}

static void test_can_link__can_fd_sends_fd_frames_and_reads_fd_and_classic_feedback(void **state)
{
    (void)state;
    hf_can_link_close(&g_link);
    g_f.mtu = (unsigned)CANFD_MTU;
    hf_can_link_config_t c = cfg();
    c.fd = true;
    c.brs = true;
    assert_int_equal(hf_can_link_open(&g_link, &c, &g_ops), HF_CAN_SOCK_OK);
    enter_dp();
    const uint32_t first = g_f.n_log;
    tick(0);
    /* the heartbeat and one ThrCmd per thruster, each one whole struct canfd_frame, FDF + BRS,
       the same 8 bytes the codec packs (Counter and CRC) */
    assert_int_equal(g_f.n_log - first, N_THR + 1u);
    for (uint32_t j = first; j < g_f.n_log; ++j) {
        assert_int_equal(g_f.log_mtu[j], CANFD_MTU);
        assert_int_equal(g_f.log_flags[j], CANFD_FDF | CANFD_BRS);
        hf_can_frame_t f = {g_f.log[j].can_id, g_f.log[j].can_dlc, {0}};
        memcpy(f.data, g_f.log[j].data, 8);
        if (f.id == HF_CAN_ID_HEARTBEAT) {
            hf_can_heartbeat_t hb;
            assert_int_equal(hf_can_unpack_heartbeat(&f, &hb), HF_CAN_OK);
        } else {
            hf_can_thr_cmd_t cmd;
            assert_int_equal(hf_can_unpack_thr_cmd(&f, &cmd), HF_CAN_OK);
        }
    }
    /* feedback as FD frames from drives 0..4, as a classic frame from drive 5: all accepted */
    for (uint32_t i = 0; i < N_THR; ++i) {
        hf_can_frame_t f = fb_frame(i, 0u);
        if (i < 5u) {
            fake_can_push_fd(&g_f, f.id, f.len, f.data, CANFD_FDF | CANFD_BRS);
        } else {
            fake_can_push_frame(&g_f, &f);
        }
    }
    /* an FD frame of 12 bytes under a feedback identifier: not a holdfast frame, counted */
    uint8_t twelve[12] = {0};
    fake_can_push_fd(&g_f, HF_CAN_ID_THR_FB + 1u, 12u, twelve, CANFD_FDF);
    tick(PERIOD_US);
    assert_int_equal(g_link.count.rx_fb, N_THR);
    assert_int_equal(g_link.rx.counters.rx_fd, 5u);
    assert_int_equal(g_link.rx.counters.rx_long, 1u);
    assert_int_equal(g_app.ready, 0x3F);
    /* an interface without FD (MTU 16): every frame fails (EINVAL), counted, the loop goes on */
    g_f.mtu = (unsigned)CAN_MTU;
    const uint32_t failed = g_link.count.tx_failed;
    tick(2 * PERIOD_US);
    assert_int_equal(g_link.count.tx_failed - failed, N_THR + 1u);
    assert_int_equal(g_link.tx.counters.tx_errors, N_THR + 1u);
    assert_int_equal(g_link.tx.last_errno, EINVAL);
}

static void test_can_link__bad_configuration_is_refused(void **state)
{
    (void)state;
    hf_can_link_close(&g_link);
    hf_can_link_config_t c = cfg();
    c.n_thrusters = 0;
    assert_int_equal(hf_can_link_open(&g_link, &c, &g_ops), HF_CAN_SOCK_EARG);
    c = cfg();
    c.n_thrusters = 17;
    assert_int_equal(hf_can_link_open(&g_link, &c, &g_ops), HF_CAN_SOCK_EARG);
    c = cfg();
    c.timeout_us = 0;
    assert_int_equal(hf_can_link_open(&g_link, &c, &g_ops), HF_CAN_SOCK_EARG);
    c = cfg();
    c.fb_seq.max_lost = 15;
    assert_int_equal(hf_can_link_open(&g_link, &c, &g_ops), HF_CAN_SOCK_EARG);
    c = cfg();
    c.ifname = "can9";
    assert_int_equal(hf_can_link_open(&g_link, &c, &g_ops), HF_CAN_SOCK_EIO);
    assert_int_equal(g_link.tx.last_errno, ENODEV);
    assert_int_equal(fake_can_open_fds(&g_f), 0);
    c = cfg();
    assert_int_equal(hf_can_link_open(&g_link, &c, &g_ops), HF_CAN_SOCK_OK);
}

int main(void)
{
#define T(f) cmocka_unit_test_setup_teardown(f, setup, teardown)
    const struct CMUnitTest tests[] = {
        T(test_can_link__command_frames_decode_to_exactly_the_commands_values),
        T(test_can_link__a_value_the_wire_cannot_carry_is_sent_invalid),
        T(test_can_link__a_drive_reporting_a_fault_is_allocated_away_in_that_tick),
        T(test_can_link__a_silent_drive_is_not_ready_after_the_timeout_and_back_when_heard),
        T(test_can_link__after_a_timeout_the_first_frame_with_a_good_crc_resyncs_the_counter),
        T(test_can_link__a_drive_never_heard_is_not_ready_once_the_timeout_has_passed),
        T(test_can_link__bad_crc_and_replayed_counter_are_refused),
        T(test_can_link__a_full_queue_drops_frames_counted_and_the_next_tick_sends),
        T(test_can_link__error_frames_and_bus_off_are_counted_and_feedback_still_read),
        T(test_can_link__interface_down_and_back_drives_time_out_then_recover),
        T(test_can_link__latency_from_the_own_frames_socket_timestamps),
        T(test_can_link__can_fd_sends_fd_frames_and_reads_fd_and_classic_feedback),
        T(test_can_link__bad_configuration_is_refused),
    };
#undef T
    return cmocka_run_group_tests(tests, NULL, NULL);
}
