// hf-controller's logic (firmware/app/hf_controller_app.h) driven with encoded LCM messages and
// no socket: modes, the lockstep period and seq, operating limits of set points and waypoints
// (a refused one is counted and the previous stays), readiness from the drives' fault bits
// (zero thrust in the same tick), and commands finite and within the vessel file's ratings.
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "hf_controller_app.h"
#include "hf_vessel_load.h"
#include "test_msgs.h"

#define PERIOD_US 500000
#define PI        3.14159265358979323846

static hf_vessel_t g_tanker;
static hf_ctlapp_t g_app;
static uint8_t g_buf[TM_BUF];
static holdfast_thruster_command_t g_cmd;
static holdfast_controller_status_t g_st;

static int setup(void **state)
{
    (void)state;
    char err[256];
    if (hf_vessel_load(HF_SOURCE_DIR "/config/vessels/shuttle_tanker.toml", &g_tanker, err,
                       sizeof err) != HF_PORT_OK) {
        fprintf(stderr, "%s\n", err);
        return -1;
    }
    return 0;
}

static void rx(hf_bridge_rx_t chan, int n)
{
    hf_ctlapp_rx(&g_app, chan, g_buf, (size_t)n);
}

/// Deliver a measurement of the body origin at (x, y, psi), then tick (lockstep).
static void meas_tick(int64_t seq, double x, double y, double psi)
{
    rx(HF_BRIDGE_RX_MEAS, tm_meas(g_buf, seq, PERIOD_US, x, y, psi, NAN, TM_VALID_PH, TM_VALID_PH));
    hf_ctlapp_tick_in_t ti;
    memset(&ti, 0, sizeof(ti));
    ti.now_us = 1000 + seq;
    ti.lockstep = true;
    hf_ctlapp_tick(&g_app, &ti, &g_cmd, &g_st);
}

static double abs_thrust_sum(void)
{
    double s = 0.0;
    for (int i = 0; i < g_cmd.n_thrusters; ++i) {
        s += fabs(g_cmd.thrust_N[i]);
    }
    return s;
}

/// Every command of the tick finite and within its thruster's rating / angle range.
static void assert_command_within_ratings(void)
{
    assert_int_equal(g_cmd.n_thrusters, (int)g_tanker.n_thrusters);
    for (uint32_t i = 0; i < g_tanker.n_thrusters; ++i) {
        const hf_thruster_cfg_t *t = &g_tanker.thr[i];
        assert_true(isfinite(g_cmd.thrust_N[i]) && isfinite(g_cmd.rpm[i]) &&
                    isfinite(g_cmd.angle_rad[i]));
        assert_true(g_cmd.thrust_N[i] <= t->max_fwd_N * (1 + 1e-9));
        assert_true(g_cmd.thrust_N[i] >= -t->max_rev_N * (1 + 1e-9) - 1e-9);
        if (t->type == HF_THR_MAIN_RUDDER || t->type == HF_THR_AZIMUTH) {
            assert_true(g_cmd.angle_rad[i] >= t->angle_min_rad - 1e-9 &&
                        g_cmd.angle_rad[i] <= t->angle_max_rad + 1e-9);
        }
    }
}

/// The body origin that puts the tanker's control point (120 m ahead) at (x, y) for heading psi.
static void origin_for_cp(double x, double y, double psi, double *ox, double *oy)
{
    *ox = x - cos(psi) * g_tanker.control_point_m[0];
    *oy = y - sin(psi) * g_tanker.control_point_m[0];
}

static void test_ctlapp__idle_until_a_set_point_then_dp(void **state)
{
    (void)state;
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    for (int64_t k = 0; k < 5; ++k) {
        meas_tick(k, 120.0, 0.0, PI);
        assert_int_equal(g_cmd.mode, HOLDFAST_THRUSTER_COMMAND_T_MODE_IDLE);
        assert_int_equal(g_cmd.enabled_mask, 0);
        assert_true(abs_thrust_sum() == 0.0);
        assert_int_equal(g_cmd.seq, k); /* lockstep: answers the measurement */
    }
    assert_int_equal(g_app.count.core_ticks, 0);
    /* DP 30 m east of the present control point (which is at the origin) */
    rx(HF_BRIDGE_RX_SETPOINT, tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 0.0, 30.0, PI, NAN));
    for (int64_t k = 5; k < 40; ++k) {
        meas_tick(k, 120.0, 0.0, PI);
        assert_command_within_ratings();
    }
    assert_int_equal(g_cmd.mode, HOLDFAST_THRUSTER_COMMAND_T_MODE_DP);
    assert_int_equal(g_st.mode, HOLDFAST_CONTROLLER_STATUS_T_MODE_DP);
    assert_int_equal(g_cmd.enabled_mask, 0x3f);
    assert_true(abs_thrust_sum() > 1e3);
    assert_int_equal(g_st.n_refused, 0);
    /* the control point is 30 m from the set point */
    assert_true(fabs(g_st.cp_distance_m - 30.0) < 1.0);
    /* back to IDLE: all stop in the next tick */
    rx(HF_BRIDGE_RX_SETPOINT,
       tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_IDLE, NAN, NAN, NAN, NAN));
    meas_tick(40, 120.0, 0.0, PI);
    assert_true(abs_thrust_sum() == 0.0);
    assert_int_equal(g_cmd.enabled_mask, 0);
}

static void test_ctlapp__lockstep_learns_the_period_and_answers_each_seq(void **state)
{
    (void)state;
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.0), HF_OK);
    rx(HF_BRIDGE_RX_SETPOINT, tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 0.0, 0.0, PI, NAN));
    meas_tick(0, 120.0, 0.0, PI); /* seq 0: sim time 0, no period yet: zero reply */
    assert_int_equal(g_cmd.seq, 0);
    assert_false(g_app.core_ok);
    assert_int_equal(g_app.count.before_period, 1);
    meas_tick(1, 120.0, 0.0, PI);
    assert_true(g_app.core_ok);
    assert_true(fabs(g_app.dt_s - 0.5) < 1e-12);
    assert_int_equal(g_cmd.seq, 1);
    assert_int_equal(g_cmd.meas_sim_time_us, PERIOD_US);
    for (int64_t k = 2; k < 10; ++k) {
        meas_tick(k, 120.0, 0.0, PI);
        assert_int_equal(g_cmd.seq, k);
        assert_int_equal(g_st.seq, k);
    }
    assert_int_equal(g_app.count.period_mismatch, 0);
    /* a gap in the sim-time spacing is noticed */
    meas_tick(12, 120.0, 0.0, PI);
    assert_int_equal(g_app.count.period_mismatch, 0); /* seq 12 at 12 T: consistent */
    rx(HF_BRIDGE_RX_MEAS,
       tm_meas(g_buf, 13, PERIOD_US + 1000, 120.0, 0.0, PI, NAN, TM_VALID_PH, TM_VALID_PH));
    hf_ctlapp_tick_in_t ti = {1, true, 0, 0, 0};
    hf_ctlapp_tick(&g_app, &ti, &g_cmd, &g_st);
    assert_int_equal(g_app.count.period_mismatch, 1);
    /* a new plant run with another period (0.1 s): its mission, then seq 0, 1, ... again */
    rx(HF_BRIDGE_RX_SETPOINT, tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 5.0, 0.0, PI, NAN));
    for (int64_t k = 0; k < 4; ++k) {
        rx(HF_BRIDGE_RX_MEAS,
           tm_meas(g_buf, k, 100000, 120.0, 0.0, PI, NAN, TM_VALID_PH, TM_VALID_PH));
        hf_ctlapp_tick(&g_app, &ti, &g_cmd, &g_st);
        assert_int_equal(g_cmd.seq, k);
    }
    assert_int_equal(g_app.count.restarts, 1);
    assert_true(fabs(g_app.dt_s - 0.1) < 1e-12);
    assert_int_equal(g_app.mode, HF_BRIDGE_MODE_DP);
    assert_true(g_app.target[0] == 5.0);
}

static void test_ctlapp__refused_set_point_is_counted_and_the_previous_kept(void **state)
{
    (void)state;
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    const double lim = (double)hf_ctlapp_max_sp_dist_m(&g_tanker);
    assert_true(fabs(lim - 2780.0) < 1e-9); /* max(10 L, 200 m), L = 278 m */
    rx(HF_BRIDGE_RX_SETPOINT, tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 10.0, 0.0, PI, NAN));
    for (int64_t k = 0; k < 5; ++k) {
        meas_tick(k, 120.0, 0.0, PI);
    }
    assert_int_equal(g_app.mode, HF_BRIDGE_MODE_DP);
    assert_true(g_app.target[0] == 10.0 && g_app.target[1] == 0.0);
    /* beyond the limit (from the control point at the origin), just inside, and bad content */
    rx(HF_BRIDGE_RX_SETPOINT,
       tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, lim + 1.0, 0.0, PI, NAN));
    meas_tick(5, 120.0, 0.0, PI);
    assert_int_equal(g_app.count.sp_refused, 1);
    assert_int_equal(g_st.n_refused, 1);
    assert_true(g_app.target[0] == 10.0 && g_app.target[1] == 0.0);
    assert_int_equal(g_app.mode, HF_BRIDGE_MODE_DP);
    rx(HF_BRIDGE_RX_SETPOINT,
       tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 0.0, 0.0, INFINITY, NAN));
    meas_tick(6, 120.0, 0.0, PI);
    assert_int_equal(g_st.n_refused, 2);
    assert_true(g_app.target[0] == 10.0 && fabs(fabs(g_app.target[2]) - PI) < 1e-9);
    /* speed limit above the vessel's */
    holdfast_setpoint_t raw;
    int n = tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 20.0, 0.0, PI, NAN);
    assert_true(holdfast_setpoint_t_decode(g_buf, 0, n, &raw) == n);
    raw.max_speed[0] = 2.0 * (double)g_tanker.max_speed[0];
    n = holdfast_setpoint_t_encode(g_buf, 0, TM_BUF, &raw);
    rx(HF_BRIDGE_RX_SETPOINT, n);
    meas_tick(7, 120.0, 0.0, PI);
    assert_int_equal(g_st.n_refused, 3);
    assert_true(g_app.target[0] == 10.0);
    /* inside the limit: accepted */
    rx(HF_BRIDGE_RX_SETPOINT,
       tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, lim - 1.0, 0.0, PI, NAN));
    meas_tick(8, 120.0, 0.0, PI);
    assert_int_equal(g_st.n_refused, 3);
    assert_true(g_app.target[0] == lim - 1.0);
    /* NaN = hold the present position and heading */
    rx(HF_BRIDGE_RX_SETPOINT, tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, NAN, NAN, NAN, NAN));
    meas_tick(9, 120.0, 0.0, PI);
    assert_true(fabs(g_app.target[0]) < 1.0 && fabs(g_app.target[1]) < 1.0);
    assert_true(fabs(fabs(g_app.target[2]) - PI) < 0.01);
}

static void test_ctlapp__failed_thruster_gets_zero_thrust_in_the_same_tick(void **state)
{
    (void)state;
    const int32_t bits[2] = {HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_FAILED,
                             HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_POWER_LOST};
    for (int b = 0; b < 2; ++b) {
        assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
        rx(HF_BRIDGE_RX_FEEDBACK, tm_feedback(g_buf, 6, NULL));
        /* DP target 40 m to starboard of the control point: every thruster has work to do */
        rx(HF_BRIDGE_RX_SETPOINT,
           tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 0.0, -40.0, PI, NAN));
        int64_t k = 0;
        for (; k < 60; ++k) {
            meas_tick(k, 120.0, 0.0, PI);
        }
        /* the thruster with the largest |thrust| fails */
        int big = 0;
        for (int i = 1; i < 6; ++i) {
            if (fabs(g_cmd.thrust_N[i]) > fabs(g_cmd.thrust_N[big])) {
                big = i;
            }
        }
        assert_true(fabs(g_cmd.thrust_N[big]) > 1e3);
        int32_t flags[6] = {0, 0, 0, 0, 0, 0};
        flags[big] = bits[b];
        rx(HF_BRIDGE_RX_FEEDBACK, tm_feedback(g_buf, 6, flags));
        meas_tick(k++, 120.0, 0.0, PI);
        assert_true(g_cmd.thrust_N[big] == 0.0);
        assert_true(g_cmd.rpm[big] == 0.0);
        assert_int_equal(g_cmd.enabled_mask & (1 << big), 0);
        assert_int_equal(g_st.available_mask, 0x3f & ~(1 << big));
        assert_true(abs_thrust_sum() > 1e3); /* the others carry on */
        assert_command_within_ratings();
        /* and recovery puts it back */
        rx(HF_BRIDGE_RX_FEEDBACK, tm_feedback(g_buf, 6, NULL));
        meas_tick(k++, 120.0, 0.0, PI);
        assert_int_equal(g_st.available_mask, 0x3f);
        assert_int_equal(g_app.count.ready_changes, 2);
    }
}

static void test_ctlapp__nan_measurement_is_counted_and_not_fused(void **state)
{
    (void)state;
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    rx(HF_BRIDGE_RX_SETPOINT, tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 0.0, 0.0, PI, NAN));
    for (int64_t k = 0; k < 10; ++k) {
        meas_tick(k, 120.0, 0.0, PI);
    }
    const double x0 = g_st.est_pose[0];
    rx(HF_BRIDGE_RX_MEAS,
       tm_meas(g_buf, 10, PERIOD_US, NAN, 1e9, PI, NAN, TM_VALID_PH, TM_VALID_PH));
    hf_ctlapp_tick_in_t ti = {1, true, 0, 0, 0};
    hf_ctlapp_tick(&g_app, &ti, &g_cmd, &g_st);
    assert_int_equal(g_app.count.meas_bad, 1);
    assert_int_equal(g_st.n_bad_meas, 1);
    assert_true((g_st.flags & HOLDFAST_CONTROLLER_STATUS_T_FLAG_MEAS_INVALID) != 0);
    assert_true((g_st.flags & HOLDFAST_CONTROLLER_STATUS_T_FLAG_MEAS_STALE) != 0);
    assert_true(isfinite(g_st.est_pose[0]) && fabs(g_st.est_pose[0] - x0) < 1.0);
    assert_int_equal(g_cmd.seq, 10); /* still answered */
    assert_command_within_ratings();
    /* a wrong-size measurement: dropped, no tick input, counted */
    const int n = tm_meas(g_buf, 11, PERIOD_US, 120.0, 0.0, PI, NAN, TM_VALID_PH, TM_VALID_PH);
    hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_MEAS, g_buf, (size_t)n - 3U);
    assert_false(g_app.meas_new);
    assert_int_equal(g_app.count.dropped[HF_BRIDGE_RX_MEAS], 1);
}

static void test_ctlapp__track_needs_waypoints_within_the_limits(void **state)
{
    (void)state;
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    rx(HF_BRIDGE_RX_SETPOINT, tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 0.0, 0.0, PI, NAN));
    meas_tick(0, 120.0, 0.0, PI);
    /* TRACK before any waypoints: refused, DP stays */
    rx(HF_BRIDGE_RX_SETPOINT,
       tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_TRACK, NAN, NAN, NAN, NAN));
    meas_tick(1, 120.0, 0.0, PI);
    assert_int_equal(g_app.count.wp_refused, 1);
    assert_int_equal(g_app.mode, HF_BRIDGE_MODE_DP);
    /* a second waypoint 3 km from the first: refused at TRACK time */
    const double far_n[2] = {0.0, 3000.0}, far_e[2] = {100.0, 100.0};
    rx(HF_BRIDGE_RX_WAYPOINTS, tm_waypoints(g_buf, 2, far_n, far_e));
    rx(HF_BRIDGE_RX_SETPOINT,
       tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_TRACK, NAN, NAN, NAN, NAN));
    meas_tick(2, 120.0, 0.0, PI);
    assert_int_equal(g_app.count.wp_refused, 2);
    assert_int_equal(g_app.mode, HF_BRIDGE_MODE_DP);
    /* a good track */
    const double nn[3] = {0.0, -200.0, -200.0}, ee[3] = {50.0, 50.0, 250.0};
    rx(HF_BRIDGE_RX_WAYPOINTS, tm_waypoints(g_buf, 3, nn, ee));
    rx(HF_BRIDGE_RX_SETPOINT,
       tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_TRACK, NAN, NAN, NAN, NAN));
    meas_tick(3, 120.0, 0.0, PI);
    assert_int_equal(g_app.count.wp_refused, 2);
    assert_int_equal(g_app.mode, HF_BRIDGE_MODE_TRACK);
    assert_int_equal(g_st.mode, HOLDFAST_CONTROLLER_STATUS_T_MODE_TRACK);
    assert_true(g_st.waypoint_index >= 0);
    /* NaN headings became the leg directions: leg 1 heads south (-pi), leg 2 east (pi/2) */
    assert_true(fabs(fabs(g_app.wp[1].psi_rad) - PI) < 1e-9);
    assert_true(fabs(g_app.wp[2].psi_rad - PI / 2) < 1e-9);
}

static void test_ctlapp__closed_loop_commands_stay_within_ratings(void **state)
{
    (void)state;
    /* The control point wanders on a slow circle round the set point; every command of 2000
     * ticks must be finite and within the ratings (saturation included). */
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    rx(HF_BRIDGE_RX_FEEDBACK, tm_feedback(g_buf, 6, NULL));
    rx(HF_BRIDGE_RX_SETPOINT, tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 0.0, 0.0, PI, NAN));
    uint32_t saturated = 0;
    for (int64_t k = 0; k < 2000; ++k) {
        const double t = 0.5 * (double)k;
        const double r = 5.0 + 0.05 * t; /* up to 55 m off: saturates */
        const double psi = PI + 0.2 * sin(t / 60.0);
        double ox, oy;
        origin_for_cp(r * cos(t / 200.0), r * sin(t / 200.0), psi, &ox, &oy);
        meas_tick(k, ox, oy, psi);
        assert_command_within_ratings();
        saturated += (g_st.flags & HOLDFAST_CONTROLLER_STATUS_T_FLAG_SATURATED) != 0;
    }
    print_message("closed loop: %u of 2000 ticks saturated, %u core ticks\n", saturated,
                  g_app.count.core_ticks);
    assert_int_equal(g_app.count.core_ticks, 2000);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ctlapp__idle_until_a_set_point_then_dp),
        cmocka_unit_test(test_ctlapp__lockstep_learns_the_period_and_answers_each_seq),
        cmocka_unit_test(test_ctlapp__refused_set_point_is_counted_and_the_previous_kept),
        cmocka_unit_test(test_ctlapp__failed_thruster_gets_zero_thrust_in_the_same_tick),
        cmocka_unit_test(test_ctlapp__nan_measurement_is_counted_and_not_fused),
        cmocka_unit_test(test_ctlapp__track_needs_waypoints_within_the_limits),
        cmocka_unit_test(test_ctlapp__closed_loop_commands_stay_within_ratings),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
