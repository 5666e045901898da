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
#include <unistd.h>
#include <errno.h>
#include <stdlib.h>
#include <cmocka.h>

#include "hf_controller_app.h"
#include "hf_vessel_load.h"
#include "test_msgs.h"

#define PERIOD_US 500000
#define PI        3.14159265358979323846

static hf_vessel_t g_tanker;
static hf_vessel_t g_rov;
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
    if (hf_vessel_load(HF_SOURCE_DIR "/config/vessels/rov_ukwial.toml", &g_rov, err, sizeof err) !=
        HF_PORT_OK) {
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
static void assert_command_within_ratings_of(const hf_vessel_t *v)
{
    assert_int_equal(g_cmd.n_thrusters, (int)v->n_thrusters);
    for (uint32_t i = 0; i < v->n_thrusters; ++i) {
        const hf_thruster_cfg_t *t = &v->thr[i];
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

static void assert_command_within_ratings(void)
{
    assert_command_within_ratings_of(&g_tanker);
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

/// In lockstep the app ticks only when a measurement comes: a plant paused for 30 s of wall
/// time (a loaded machine) must not make every later measurement "from the future".
static void test_ctlapp__lockstep_survives_a_long_wall_clock_pause(void **state)
{
    (void)state;
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.0), HF_OK);
    rx(HF_BRIDGE_RX_SETPOINT, tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 0.0, 0.0, PI, NAN));
    holdfast_measurement_t m;
    int64_t wall_us = 1700000000000000LL;
    for (int64_t k = 0; k < 40; ++k) {
        wall_us += (k == 20) ? 30000000LL : PERIOD_US; /* 30 s pause before seq 20 */
        memset(&m, 0, sizeof m);
        m.timestamp_us = wall_us;
        m.sim_time_us = k * PERIOD_US;
        m.seq = k;
        m.pos_ned_m[0] = 120.0;
        m.heading_rad = PI;
        m.valid = m.fresh = TM_VALID_PH;
        const int n = holdfast_measurement_t_encode(g_buf, 0, TM_BUF, &m);
        rx(HF_BRIDGE_RX_MEAS, n);
        hf_ctlapp_tick_in_t ti;
        memset(&ti, 0, sizeof(ti));
        ti.now_us = wall_us + 2000; /* the controller's clock, 2 ms after the stamp */
        ti.lockstep = true;
        hf_ctlapp_tick(&g_app, &ti, &g_cmd, &g_st);
        assert_int_equal(g_cmd.seq, k); /* every one answered, the one after the pause too */
    }
    assert_int_equal(g_st.n_meas_rejected[HOLDFAST_CONTROLLER_STATUS_T_REJ_TIME_FUTURE], 0);
    /* a stamp an hour ahead is still refused in real time
     * (test_ctlapp__bad_measurements_rejected_per_reason_and_never_fused) */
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

/* ---- reliability: bad input, loss, faults (docs/safety.md) ------------------------------- */

static hf_ctlapp_t g_twin;
static holdfast_thruster_command_t g_cmd2;
static holdfast_controller_status_t g_st2;

/// A measurement with every field chosen.
typedef struct {
    int64_t seq, sim_us, ts_us;
    double x, y, psi, r, depth;
    int32_t valid, fresh;
} meas_spec_t;

static int enc_meas(uint8_t *buf, const meas_spec_t *ms)
{
    holdfast_measurement_t m;
    memset(&m, 0, sizeof(m));
    m.timestamp_us = ms->ts_us;
    m.sim_time_us = ms->sim_us;
    m.seq = ms->seq;
    m.pos_ned_m[0] = ms->x;
    m.pos_ned_m[1] = ms->y;
    m.heading_rad = ms->psi;
    m.vel_body_m_s[0] = m.vel_body_m_s[1] = NAN;
    m.yaw_rate_rad_s = ms->r;
    m.depth_m = ms->depth;
    m.wind_speed_m_s = m.wind_from_body_rad = NAN;
    m.valid = ms->valid;
    m.fresh = ms->fresh;
    return holdfast_measurement_t_encode(buf, 0, TM_BUF, &m);
}

#define T0_US 1700000000000000LL

static void rt_tick(hf_ctlapp_t *a, int64_t k, holdfast_thruster_command_t *c,
                    holdfast_controller_status_t *st)
{
    hf_ctlapp_tick_in_t ti;
    memset(&ti, 0, sizeof(ti));
    ti.now_us = T0_US + k * PERIOD_US;
    hf_ctlapp_tick(a, &ti, c, st);
}

static meas_spec_t good_meas(int64_t k, double x, double y, double psi)
{
    const meas_spec_t m = {k,   k * PERIOD_US, T0_US + k * PERIOD_US, x,          y, psi,
                           NAN, NAN,           TM_VALID_PH,           TM_VALID_PH};
    return m;
}

static void test_ctlapp__bad_measurements_rejected_per_reason_and_never_fused(void **state)
{
    (void)state;
    /* Two apps, one fed the bad measurements too: their estimates must stay bit-identical. */
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    assert_int_equal(hf_ctlapp_init(&g_twin, &g_tanker, 0.5), HF_OK);
    const int n0 = tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 0.0, 0.0, PI, NAN);
    hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_SETPOINT, g_buf, (size_t)n0);
    hf_ctlapp_rx(&g_twin, HF_BRIDGE_RX_SETPOINT, g_buf, (size_t)n0);
    int64_t k = 0;
    for (; k < 40; ++k) {
        const meas_spec_t m =
            good_meas(k, 120.0 + 0.1 * sin((double)k), 0.0, PI - 0.001 * (double)k);
        const int n = enc_meas(g_buf, &m);
        hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_MEAS, g_buf, (size_t)n);
        hf_ctlapp_rx(&g_twin, HF_BRIDGE_RX_MEAS, g_buf, (size_t)n);
        rt_tick(&g_app, k, &g_cmd, &g_st);
        rt_tick(&g_twin, k, &g_cmd2, &g_st2);
    }
    /* each bad case: a position 2 m off (inside the gate: it would be fused if let through) */
    /* Each case: what is wrong (a position 2 m off in every one: inside the gate, so it would
     * be fused if it were let through), the reason expected, and what the twin gets of the same
     * message (twin_valid: the channels the app may still use, a message with one bad channel
     * keeps its good ones; -1: the twin gets nothing). */
    static const char *const what[] = {
        "NaN position",         "inf heading",       "position out of range",
        "heading out of range", "repeated seq",      "seq backwards",
        "sim time backwards",   "sim time repeated", "wall timestamp 1 h ahead",
        "sim time 1 day ahead", "seq 10^12 ahead"};
    const int nb = (int)(sizeof(what) / sizeof(what[0]));
    for (int i = 0; i < nb; ++i, ++k) {
        const int64_t acc = g_app.acc_seq, acc_us = g_app.acc_sim_us;
        meas_spec_t m = good_meas(acc + 1, 122.0, 0.0, PI - 0.0005 * (double)i);
        m.sim_us = acc_us + PERIOD_US;
        m.ts_us = T0_US + k * PERIOD_US;
        int reason = 0;
        int32_t twin = -1;
        switch (i) {
        case 0:
            m.x = NAN;
            reason = HOLDFAST_CONTROLLER_STATUS_T_REJ_NONFINITE;
            twin = HOLDFAST_MEASUREMENT_T_VALID_HEADING;
            break;
        case 1:
            m.psi = INFINITY;
            reason = HOLDFAST_CONTROLLER_STATUS_T_REJ_NONFINITE;
            twin = HOLDFAST_MEASUREMENT_T_VALID_POS;
            break;
        case 2:
            m.x = 1e8;
            reason = HOLDFAST_CONTROLLER_STATUS_T_REJ_RANGE;
            twin = HOLDFAST_MEASUREMENT_T_VALID_HEADING;
            break;
        case 3:
            m.psi = 10.0;
            reason = HOLDFAST_CONTROLLER_STATUS_T_REJ_RANGE;
            twin = HOLDFAST_MEASUREMENT_T_VALID_POS;
            break;
        case 4:
            m.seq = acc;
            reason = HOLDFAST_CONTROLLER_STATUS_T_REJ_SEQ_REPEATED;
            break;
        case 5:
            m.seq = acc - 5;
            reason = HOLDFAST_CONTROLLER_STATUS_T_REJ_SEQ_BACKWARDS;
            break;
        case 6:
            m.sim_us = acc_us - 3 * PERIOD_US;
            reason = HOLDFAST_CONTROLLER_STATUS_T_REJ_TIME_BACKWARDS;
            break;
        case 7:
            m.sim_us = acc_us;
            reason = HOLDFAST_CONTROLLER_STATUS_T_REJ_TIME_BACKWARDS;
            break;
        case 8:
            m.ts_us += 3600000000LL;
            reason = HOLDFAST_CONTROLLER_STATUS_T_REJ_TIME_FUTURE;
            break;
        case 9:
            m.sim_us += 86400000000LL;
            reason = HOLDFAST_CONTROLLER_STATUS_T_REJ_TIME_FUTURE;
            break;
        default:
            m.seq = 1000000000000LL;
            reason = HOLDFAST_CONTROLLER_STATUS_T_REJ_TIME_FUTURE;
            break;
        }
        const int32_t before = g_st.n_meas_rejected[reason];
        const int n = enc_meas(g_buf, &m);
        hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_MEAS, g_buf, (size_t)n);
        if (twin >= 0) {
            meas_spec_t tm = m;
            tm.valid = tm.fresh = twin;
            const int nt = enc_meas(g_buf, &tm);
            hf_ctlapp_rx(&g_twin, HF_BRIDGE_RX_MEAS, g_buf, (size_t)nt);
        }
        rt_tick(&g_app, k, &g_cmd, &g_st);
        rt_tick(&g_twin, k, &g_cmd2, &g_st2);
        print_message("%-26s -> n_meas_rejected[%d] %d -> %d\n", what[i], reason, before,
                      g_st.n_meas_rejected[reason]);
        assert_int_equal(g_st.n_meas_rejected[reason], before + 1);
        for (int j = 0; j < 3; ++j) {
            assert_true(g_st.est_pose[j] == g_st2.est_pose[j]); /* never fused */
        }
        assert_command_within_ratings();
    }
    /* buffers that are not one measurement_t: truncated, extended, another type, garbage */
    const meas_spec_t gm = good_meas(k, 122.0, 0.0, PI);
    int n = enc_meas(g_buf, &gm);
    hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_MEAS, g_buf, (size_t)n - 1U);
    hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_MEAS, g_buf, (size_t)n + 8U);
    n = tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 0.0, 0.0, PI, NAN);
    hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_MEAS, g_buf, (size_t)n);
    for (int i = 0; i < 200; ++i) {
        g_buf[i] = (uint8_t)(37 * i + 11);
    }
    hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_MEAS, g_buf, 200U);
    rt_tick(&g_app, k, &g_cmd, &g_st);
    rt_tick(&g_twin, k, &g_cmd2, &g_st2);
    ++k;
    assert_int_equal(g_st.n_meas_rejected[HOLDFAST_CONTROLLER_STATUS_T_REJ_DECODE], 4);
    assert_int_equal(g_st.n_rx_dropped[HF_BRIDGE_RX_MEAS], 4);
    for (int j = 0; j < 3; ++j) {
        assert_true(g_st.est_pose[j] == g_st2.est_pose[j]);
    }
    /* A sender that restarted its count at 5 (not 0): rejected as backwards until
     * HF_CTLAPP_RESYNC_N in order, then followed again. */
    for (int i = 0; i < (int)HF_CTLAPP_RESYNC_N; ++i, ++k) {
        const meas_spec_t m = {5 + i, (5 + i) * PERIOD_US, T0_US,      120.0, 0.0, PI, NAN,
                               NAN,   TM_VALID_PH,         TM_VALID_PH};
        n = enc_meas(g_buf, &m);
        hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_MEAS, g_buf, (size_t)n);
        assert_true(g_app.meas_new == (i + 1 == (int)HF_CTLAPP_RESYNC_N));
        rt_tick(&g_app, k, &g_cmd, &g_st);
    }
    assert_int_equal(g_app.count.resyncs, 1);
    assert_int_equal(g_app.acc_seq, 5 + (int64_t)HF_CTLAPP_RESYNC_N - 1);
}

static void
test_ctlapp__mission_flood_rate_limited_and_bad_missions_refused_with_reason(void **state)
{
    (void)state;
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    rx(HF_BRIDGE_RX_SETPOINT, tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 0.0, 0.0, PI, NAN));
    for (int64_t k = 0; k < 20; ++k) {
        meas_tick(k, 120.0, 0.0, PI);
    }
    assert_int_equal(g_app.mode, HF_BRIDGE_MODE_DP);
    /* 50 set points at once: 5 taken (the burst), 45 refused; the last one taken is in force */
    for (int i = 1; i <= 50; ++i) {
        rx(HF_BRIDGE_RX_SETPOINT,
           tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, (double)i, 0.0, PI, NAN));
    }
    meas_tick(20, 120.0, 0.0, PI);
    print_message("flood of 50 set points: %d refused by the rate limit, target x %.0f m\n",
                  g_st.n_rate_limited, (double)g_app.target[0]);
    assert_int_equal(g_st.n_rate_limited, 45);
    assert_int_equal(g_st.refusal, HOLDFAST_CONTROLLER_STATUS_T_REFUSE_RATE);
    assert_true(g_app.target[0] == 5.0);
    /* one per second after that: 2 ticks of 0.5 s give one more */
    meas_tick(21, 120.0, 0.0, PI);
    meas_tick(22, 120.0, 0.0, PI);
    rx(HF_BRIDGE_RX_SETPOINT, tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 7.0, 0.0, PI, NAN));
    rx(HF_BRIDGE_RX_SETPOINT, tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 8.0, 0.0, PI, NAN));
    meas_tick(23, 120.0, 0.0, PI);
    assert_true(g_app.target[0] == 7.0);
    assert_int_equal(g_st.n_rate_limited, 46);
    for (int64_t k = 24; k < 40; ++k) {
        meas_tick(k, 120.0, 0.0, PI); /* refill */
    }
    /* too many waypoints, a jump beyond the operating limit, a leg beyond it: each refused
     * with its reason, the DP target stays */
    double nn[33], ee[33];
    for (int i = 0; i < 33; ++i) {
        nn[i] = 10.0 * i;
        ee[i] = 0.0;
    }
    rx(HF_BRIDGE_RX_WAYPOINTS, tm_waypoints(g_buf, 33, nn, ee));
    meas_tick(40, 120.0, 0.0, PI);
    assert_int_equal(g_st.refusal, HOLDFAST_CONTROLLER_STATUS_T_REFUSE_WAYPOINT_COUNT);
    rx(HF_BRIDGE_RX_SETPOINT,
       tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 5000.0, 0.0, PI, NAN));
    meas_tick(41, 120.0, 0.0, PI);
    assert_int_equal(g_st.refusal, HOLDFAST_CONTROLLER_STATUS_T_REFUSE_DISTANCE);
    const double ln[2] = {0.0, 4000.0}, le[2] = {0.0, 0.0};
    rx(HF_BRIDGE_RX_WAYPOINTS, tm_waypoints(g_buf, 2, ln, le));
    rx(HF_BRIDGE_RX_SETPOINT,
       tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_TRACK, NAN, NAN, NAN, NAN));
    meas_tick(42, 120.0, 0.0, PI);
    assert_int_equal(g_st.refusal, HOLDFAST_CONTROLLER_STATUS_T_REFUSE_LEG);
    assert_int_equal(g_app.mode, HF_BRIDGE_MODE_DP);
    assert_true(g_app.target[0] == 7.0);
    /* a stop is never rate-limited */
    for (int i = 0; i < 20; ++i) {
        rx(HF_BRIDGE_RX_SETPOINT,
           tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 6.0, 0.0, PI, NAN));
    }
    rx(HF_BRIDGE_RX_SETPOINT,
       tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_IDLE, NAN, NAN, NAN, NAN));
    meas_tick(43, 120.0, 0.0, PI);
    assert_int_equal(g_app.mode, HF_BRIDGE_MODE_IDLE);
    assert_true(abs_thrust_sum() == 0.0);
}

static double max_thrust_step(const holdfast_thruster_command_t *a,
                              const holdfast_thruster_command_t *b, uint32_t n)
{
    double m = 0.0;
    for (uint32_t i = 0; i < n; ++i) {
        m = fmax(m, fabs(a->thrust_N[i] - b->thrust_N[i]));
    }
    return m;
}

/// Position loss on vessel v (compass kept), then loss of every measurement, then recovery.
static void loss_run(const hf_vessel_t *v, double x0, double depth)
{
    assert_int_equal(hf_ctlapp_init(&g_app, v, 0.5), HF_OK);
    const int32_t dbit = isfinite(depth) ? HOLDFAST_MEASUREMENT_T_VALID_DEPTH : 0;
    const int n0 = tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 5.0, 3.0, PI, depth);
    hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_SETPOINT, g_buf, (size_t)n0);
    int64_t k = 0;
    const double dr = (double)hf_ctlapp_dead_reckoning_s(v);
    meas_spec_t m;
    for (; k < 120; ++k) {
        m = good_meas(k, x0, 0.0, PI - 0.0001 * (double)(k % 7));
        m.depth = depth;
        m.valid |= dbit;
        m.fresh |= dbit;
        const int n = enc_meas(g_buf, &m);
        hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_MEAS, g_buf, (size_t)n);
        rt_tick(&g_app, k, &g_cmd, &g_st);
    }
    assert_int_equal(g_st.alarms, 0);
    /* the position reference is lost, the compass (and depth) stay */
    double t_dr = -1.0, t_lost = -1.0;
    const int64_t k_loss = k;
    for (; k < k_loss + (int64_t)(2.0 * dr / 0.5) + 20; ++k) {
        m = good_meas(k, NAN, NAN, PI - 0.0001 * (double)(k % 7));
        m.valid = HOLDFAST_MEASUREMENT_T_VALID_HEADING | dbit;
        m.fresh = m.valid;
        m.depth = depth;
        const int n = enc_meas(g_buf, &m);
        hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_MEAS, g_buf, (size_t)n);
        rt_tick(&g_app, k, &g_cmd, &g_st);
        const double t = (double)(k - k_loss + 1) * 0.5;
        if (t_dr < 0.0 && (g_st.alarms & HOLDFAST_CONTROLLER_STATUS_T_ALARM_DEAD_RECKONING)) {
            t_dr = t;
        }
        if (t_lost < 0.0 && (g_st.alarms & HOLDFAST_CONTROLLER_STATUS_T_ALARM_POSITION_LOST)) {
            t_lost = t;
        }
        assert_command_within_ratings_of(v);
    }
    print_message("%s: position lost: dead-reckoning alarm after %.1f s, position-lost safe "
                  "behaviour after %.1f s (limit %.0f s); target follows the estimate "
                  "(cp distance %.3f m), mode %d\n",
                  v->name, t_dr, t_lost, dr, g_st.cp_distance_m, g_st.mode);
    assert_true(t_dr >= HF_CTLAPP_DR_FLAG_S && t_dr <= HF_CTLAPP_DR_FLAG_S + 1.0);
    assert_true(t_lost > dr && t_lost <= dr + 1.0);
    assert_true(g_st.cp_distance_m < 0.5);
    assert_int_equal(g_st.mode, HOLDFAST_CONTROLLER_STATUS_T_MODE_DP);
    assert_true(fabs(fabs(g_app.target[2]) - PI) < 1e-6); /* the heading stays */
    /* nothing at all: the measurement-lost behaviour, thrust zero */
    double t_ml = -1.0;
    const int64_t k_ml = k;
    for (; k < k_ml + (int64_t)(2.0 * dr / 0.5) + 20; ++k) {
        rt_tick(&g_app, k, &g_cmd, &g_st);
        if (t_ml < 0.0 && (g_st.alarms & HOLDFAST_CONTROLLER_STATUS_T_ALARM_MEAS_LOST)) {
            t_ml = (double)(k - k_ml + 1) * 0.5;
        }
    }
    print_message("%s: all measurements lost: thrust zero after %.1f s\n", v->name, t_ml);
    assert_true(t_ml > dr && t_ml <= dr + 1.0);
    assert_true(abs_thrust_sum() == 0.0);
    assert_int_equal(g_cmd.enabled_mask, 0);
    /* back: a fresh start holding the present position, no thrust spike */
    double max_step = 0.0;
    holdfast_thruster_command_t prev = g_cmd;
    for (int i = 0; i < 60; ++i, ++k) {
        m = good_meas(k, x0 + 0.5, 0.0, PI - 0.0001 * (double)(k % 7));
        m.depth = depth;
        m.valid |= dbit;
        m.fresh |= dbit;
        const int n = enc_meas(g_buf, &m);
        hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_MEAS, g_buf, (size_t)n);
        rt_tick(&g_app, k, &g_cmd, &g_st);
        max_step = fmax(max_step, max_thrust_step(&g_cmd, &prev, v->n_thrusters));
        prev = g_cmd;
    }
    /* the largest step any thruster may take in one tick: its shaft-rate limit near full speed */
    double bound = 0.0;
    for (uint32_t i = 0; i < v->n_thrusters; ++i) {
        const hf_thruster_cfg_t *t = &v->thr[i];
        const double nmax = sqrt((double)t->max_fwd_N / (double)t->k_thrust_N_s2);
        const double dn = (double)t->speed_rate_rps_s * 0.5;
        bound = fmax(bound, (double)t->k_thrust_N_s2 * (nmax * nmax - (nmax - dn) * (nmax - dn)));
    }
    print_message("%s: measurements back: held at the present position (cp distance %.2f m), "
                  "largest thrust step %.0f N per tick (rate bound %.0f N)\n",
                  v->name, g_st.cp_distance_m, max_step, bound);
    assert_int_equal(g_st.alarms & 7, 0);
    assert_true(max_step <= bound * (1.0 + 1e-9));
    assert_true(g_st.cp_distance_m < 2.0);
}

static void test_ctlapp__position_loss_dead_reckons_then_the_safe_behaviour(void **state)
{
    (void)state;
    loss_run(&g_tanker, 120.0, NAN);
    loss_run(&g_rov, 0.0, 20.0);
}

static void test_ctlapp__frozen_compass_in_a_turn_is_taken_out(void **state)
{
    (void)state;
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    rx(HF_BRIDGE_RX_SETPOINT, tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, NAN, NAN, NAN, NAN));
    const double r0 = 0.3 * PI / 180.0;
    int64_t k = 0;
    for (; k < 40; ++k) {
        meas_spec_t m = good_meas(k, 120.0, 0.0, 1.0 + r0 * 0.5 * (double)k);
        m.r = r0;
        m.valid |= HOLDFAST_MEASUREMENT_T_VALID_YAW_RATE;
        m.fresh |= HOLDFAST_MEASUREMENT_T_VALID_YAW_RATE;
        const int n = enc_meas(g_buf, &m);
        hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_MEAS, g_buf, (size_t)n);
        rt_tick(&g_app, k, &g_cmd, &g_st);
    }
    const double frozen = 1.0 + r0 * 0.5 * (double)(k - 1);
    double t_det = -1.0;
    for (int i = 0; i < 40; ++i, ++k) {
        meas_spec_t m = good_meas(k, 120.0, 0.0, frozen);
        m.r = r0;
        m.valid |= HOLDFAST_MEASUREMENT_T_VALID_YAW_RATE;
        m.fresh |= HOLDFAST_MEASUREMENT_T_VALID_YAW_RATE;
        const int n = enc_meas(g_buf, &m);
        hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_MEAS, g_buf, (size_t)n);
        rt_tick(&g_app, k, &g_cmd, &g_st);
        if (t_det < 0.0 && (g_st.alarms & HOLDFAST_CONTROLLER_STATUS_T_ALARM_HEADING_FROZEN)) {
            t_det = 0.5 * (double)i;
        }
        assert_true(g_st.dead_reckoning_s == 0.0); /* the position is still fused */
        assert_command_within_ratings();
    }
    print_message("frozen compass in a 0.3 deg/s turn: taken out %.1f s after it froze, %d "
                  "samples not fused\n",
                  t_det, g_st.n_meas_rejected[HOLDFAST_CONTROLLER_STATUS_T_REJ_HEADING_FROZEN]);
    assert_true(t_det > 0.0 && t_det <= 6.0);
    assert_true(g_st.n_meas_rejected[HOLDFAST_CONTROLLER_STATUS_T_REJ_HEADING_FROZEN] > 0);
    /* a steady vessel with a steady compass is not frozen */
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    rx(HF_BRIDGE_RX_SETPOINT, tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, NAN, NAN, NAN, NAN));
    for (k = 0; k < 200; ++k) {
        meas_tick(k, 120.0, 0.0, 1.0);
    }
    assert_int_equal(g_st.alarms & HOLDFAST_CONTROLLER_STATUS_T_ALARM_HEADING_FROZEN, 0);
}

/* A drive model of the tanker's thrusters following hf-controller's commands (the plant's:
 * shaft speed ramped, thrust a first-order lag, angle slewed), reporting on HF_THR_FB. */
typedef struct {
    double n[HF_MAX_THRUSTERS], thrust[HF_MAX_THRUSTERS], angle[HF_MAX_THRUSTERS];
    double fb_rpm[HF_MAX_THRUSTERS], fb_angle[HF_MAX_THRUSTERS], fb_thrust[HF_MAX_THRUSTERS];
    int fault_at; /* which thruster is faulty (-1 none) */
    int kind;     /* 1 stop, 2 stuck angle, 3 a fifth of the thrust, 4 feedback frozen,
                   * 5 stuck angle and announced FAILED (the drive says so: taken out) */
} drives_t;

static void drives_step(drives_t *d, const hf_vessel_t *v, const holdfast_thruster_command_t *c)
{
    for (uint32_t i = 0; i < v->n_thrusters; ++i) {
        const hf_thruster_cfg_t *t = &v->thr[i];
        const bool f = d->fault_at == (int)i;
        const double on = ((c->enabled_mask >> i) & 1) ? 1.0 : 0.0;
        double target = on * c->rpm[i] / 60.0;
        if (f && d->kind == 1) {
            target = 0.0;
        }
        const double dn = (double)t->speed_rate_rps_s * 0.5;
        d->n[i] += fmax(-dn, fmin(dn, target - d->n[i]));
        double ts = (double)t->k_thrust_N_s2 * d->n[i] * fabs(d->n[i]);
        ts = fmax(-(double)t->max_rev_N, fmin((double)t->max_fwd_N, ts));
        if (f && d->kind == 3) {
            ts *= 0.2; /* a fouled propeller: a fifth of the thrust at the right speed */
        }
        if (f && d->kind == 1) {
            ts = 0.0;
        }
        d->thrust[i] += (ts - d->thrust[i]) * (1.0 - exp(-0.5 / (double)t->time_const_s));
        const bool turns = t->type == HF_THR_AZIMUTH || t->type == HF_THR_MAIN_RUDDER;
        if (turns && !(f && (d->kind == 2 || d->kind == 5))) {
            const double da = (double)t->angle_rate_rad_s * 0.5;
            /* full rotation: the short way round, as the plant does */
            const double e = remainder(c->angle_rad[i] - d->angle[i], 2.0 * PI);
            d->angle[i] = remainder(d->angle[i] + fmax(-da, fmin(da, e)), 2.0 * PI);
        }
        if (!(f && d->kind == 4)) {
            d->fb_rpm[i] = 60.0 * d->n[i];
            d->fb_angle[i] = d->angle[i];
            d->fb_thrust[i] = d->thrust[i];
        }
    }
}

static int enc_fb(uint8_t *buf, const drives_t *d, uint32_t n, int64_t k)
{
    holdfast_thruster_feedback_t f;
    memset(&f, 0, sizeof(f));
    f.timestamp_us = T0_US + k * PERIOD_US;
    f.sim_time_us = k * PERIOD_US;
    f.n_thrusters = (int32_t)n;
    for (uint32_t i = 0; i < n; ++i) {
        f.rpm[i] = d->fb_rpm[i];
        f.angle_rad[i] = d->fb_angle[i];
        f.thrust_N[i] = d->fb_thrust[i];
        if (d->kind == 5 && d->fault_at == (int)i) {
            f.fault_flags[i] = HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_FAILED;
        }
    }
    return holdfast_thruster_feedback_t_encode(buf, 0, TM_BUF, &f);
}

/// One run of the tanker in DP against the drive model: 200 s healthy, then `kind` injected into
/// thruster `big` (kind 0: none) and 100 s more with a moved set point (the commands keep
/// changing). Returns the detection time (-1 none); *others = the other thrusters' |thrust| sum
/// at the end; *most_loaded = the most loaded thruster at the injection (sel 0: any, 1: an
/// azimuth, 2: not the main propeller, which the allocation leaves idle when the set point moves).
/* After the detection in fault_run: the largest |thrust| commanded to the faulty thruster, the
 * largest difference between its commanded angle and the angle its drive is at (from 2 s
 * after the detection), the largest |tau achieved - demand| (N, N, N m; 1 kN = 1 kN m / 1 m),
 * and the largest thrust utilisation of the others. */
static double g_fr_big_thrust, g_fr_angle_err, g_fr_tau_err[3], g_fr_util;

static double fault_run(int kind, int sel, int big, double *others, int *most_loaded)
{
    g_fr_big_thrust = g_fr_angle_err = g_fr_util = 0.0;
    g_fr_tau_err[0] = g_fr_tau_err[1] = g_fr_tau_err[2] = 0.0;
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    static drives_t d;
    memset(&d, 0, sizeof(d));
    d.fault_at = -1;
    rx(HF_BRIDGE_RX_SETPOINT,
       tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 0.0, -3.0, PI - 0.05, NAN));
    int64_t k = 0;
    for (; k < 400; ++k) {
        meas_tick(k, 120.0, 0.0, PI + 0.0001 * (double)(k % 5));
        drives_step(&d, &g_tanker, &g_cmd);
        rx(HF_BRIDGE_RX_FEEDBACK, enc_fb(g_buf, &d, g_tanker.n_thrusters, k));
    }
    assert_int_equal(g_st.alarms & HOLDFAST_CONTROLLER_STATUS_T_ALARM_THRUSTER_FAULT, 0);
    *most_loaded = -1;
    for (int i = 0; i < (int)g_tanker.n_thrusters; ++i) {
        const hf_thruster_type_t ty = g_tanker.thr[i].type;
        const bool ok = sel == 0 || (sel == 1 && ty == HF_THR_AZIMUTH) ||
                        (sel == 2 && ty != HF_THR_MAIN_RUDDER);
        if (ok &&
            (*most_loaded < 0 || fabs(g_cmd.thrust_N[i]) > fabs(g_cmd.thrust_N[*most_loaded]))) {
            *most_loaded = i;
        }
    }
    if (big < 0) {
        big = *most_loaded;
    }
    d.fault_at = kind > 0 ? big : -1;
    d.kind = kind;
    if (kind == 2 || kind == 5) {
        /* stuck 60 degrees off the command (the plant's stuck angle takes a value too) */
        d.angle[big] = remainder(d.angle[big] + PI / 3.0, 2.0 * PI);
    }
    double t_det = -1.0;
    rx(HF_BRIDGE_RX_SETPOINT,
       tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 0.0, 3.0, PI + 0.05, NAN));
    const int64_t k0 = k;
    for (; k < k0 + 200; ++k) {
        meas_tick(k, 120.0, 0.0, PI + 0.0001 * (double)(k % 5));
        drives_step(&d, &g_tanker, &g_cmd);
        rx(HF_BRIDGE_RX_FEEDBACK, enc_fb(g_buf, &d, g_tanker.n_thrusters, k));
        if (t_det < 0.0 && ((g_st.available_mask & (1 << big)) == 0 || g_st.thr_fault[big] != 0)) {
            t_det = 0.5 * (double)(k - k0 + 1);
        }
        assert_command_within_ratings();
        if (t_det > 0.0 && 0.5 * (double)(k - k0 + 1) > t_det + 2.0) {
            g_fr_big_thrust = fmax(g_fr_big_thrust, fabs(g_cmd.thrust_N[big]));
            if ((g_cmd.enabled_mask & (1 << big)) != 0) {
                g_fr_angle_err = fmax(g_fr_angle_err,
                                      fabs(remainder(g_cmd.angle_rad[big] - d.angle[big], 2 * PI)));
            }
            for (int j = 0; j < 3; ++j) {
                g_fr_tau_err[j] =
                    fmax(g_fr_tau_err[j], fabs(g_st.tau_alloc[j] - g_st.tau_demand[j]));
            }
            for (int i = 0; i < (int)g_tanker.n_thrusters; ++i) {
                if (i != big) {
                    const hf_thruster_cfg_t *t = &g_tanker.thr[i];
                    const double r =
                        g_cmd.thrust_N[i] >= 0 ? (double)t->max_fwd_N : (double)t->max_rev_N;
                    g_fr_util = fmax(g_fr_util, r > 0 ? fabs(g_cmd.thrust_N[i]) / r : 0.0);
                }
            }
        }
    }
    *others = 0.0;
    for (int i = 0; i < (int)g_tanker.n_thrusters; ++i) {
        *others += i == big ? 0.0 : fabs(g_cmd.thrust_N[i]);
    }
    return t_det;
}

static void test_ctlapp__thruster_faults_found_from_feedback_and_reallocated(void **state)
{
    (void)state;
    static const char *const names[5] = {"", "stopped", "stuck angle", "not following (fouled)",
                                         "feedback frozen"};
    static const int32_t bits[5] = {0, HOLDFAST_CONTROLLER_STATUS_T_THR_STOPPED,
                                    HOLDFAST_CONTROLLER_STATUS_T_THR_STUCK_ANGLE,
                                    HOLDFAST_CONTROLLER_STATUS_T_THR_NOT_FOLLOWING,
                                    HOLDFAST_CONTROLLER_STATUS_T_THR_FEEDBACK_FROZEN};
    for (int kind = 1; kind <= 4; ++kind) {
        int big = -1, ml = -1;
        double others_healthy = 0.0, others = 0.0;
        /* the healthy twin: no fault, no detection, which thruster is the most loaded */
        const int sel = kind == 2 ? 1 : (kind == 4 ? 2 : 0);
        assert_true(fault_run(0, sel, -1, &others_healthy, &big) < 0.0);
        const double t_det = fault_run(kind, sel, big, &others, &ml);
        print_message("%-24s thruster %d (No.%d): detected after %4.1f s, fault bits 0x%x; the "
                      "others' |thrust| %5.0f kN (healthy run: %5.0f kN), tau achieved - demand "
                      "[%.1f %.1f] kN [%.1f] MN m, flags 0x%x\n",
                      names[kind], big, g_tanker.thr[big].id, t_det, g_st.thr_fault[big],
                      others * 1e-3, others_healthy * 1e-3,
                      (g_st.tau_alloc[0] - g_st.tau_demand[0]) * 1e-3,
                      (g_st.tau_alloc[1] - g_st.tau_demand[1]) * 1e-3,
                      (g_st.tau_alloc[2] - g_st.tau_demand[2]) * 1e-6, g_st.flags);
        /* a frozen report shows only once the command has moved (1 % of the rating here takes
         * half a minute of a slowly moving set point) */
        assert_true(t_det > 0.0 && t_det <= (kind == 4 ? 60.0 : 20.0));
        assert_int_equal(g_st.thr_fault[big], bits[kind]);
        assert_true((g_st.alarms & HOLDFAST_CONTROLLER_STATUS_T_ALARM_THRUSTER_FAULT) != 0);
        for (int i = 0; i < (int)g_tanker.n_thrusters; ++i) {
            if (i != big) {
                assert_int_equal(g_st.thr_fault[i], 0); /* no other one blamed */
            }
        }
        if (kind != 2) {
            assert_true(g_cmd.thrust_N[big] == 0.0 && (g_cmd.enabled_mask & (1 << big)) == 0);
            assert_true(others > others_healthy); /* re-allocated: the others took the load */
            continue;
        }
        /* Stuck angle: the azimuth stays in use at the angle it is stuck at (its thrust along
         * that angle only), the demand is still met; against the same fault with the drive
         * announcing FAILED (taken out), the others carry less. */
        const double big_thrust = g_fr_big_thrust, angle_err = g_fr_angle_err;
        const double tau_err[3] = {g_fr_tau_err[0], g_fr_tau_err[1], g_fr_tau_err[2]};
        const double util = g_fr_util;
        assert_true((g_cmd.enabled_mask & (1 << big)) != 0 &&
                    (g_st.available_mask & (1 << big)) != 0);
        assert_true(g_app.fixed_mask == (hf_mask_t)(1U << big));
        double others_removed = 0.0;
        const double t_rm = fault_run(5, sel, big, &others_removed, &ml);
        assert_true(t_rm > 0.0 && (g_cmd.enabled_mask & (1 << big)) == 0);
        print_message("stuck angle, used at its angle: No.%d commanded up to %.0f kN at the angle "
                      "it is stuck at (largest angle difference %.2f deg), tau achieved - demand "
                      "at most [%.1f %.1f] kN [%.2f] MN m, the others' largest utilisation %.0f %% "
                      "against %.0f %% with it taken out; the others' |thrust| %.0f kN (taken "
                      "out: %.0f kN)\n",
                      g_tanker.thr[big].id, big_thrust * 1e-3, angle_err * 180.0 / PI,
                      tau_err[0] * 1e-3, tau_err[1] * 1e-3, tau_err[2] * 1e-6, 100.0 * util,
                      100.0 * g_fr_util, others * 1e-3, others_removed * 1e-3);
        assert_true(big_thrust > 0.02 * (double)g_tanker.thr[big].max_fwd_N);
        assert_true(angle_err <= 1.5 * PI / 180.0);
        assert_true(others < others_removed);
        assert_true(util <= g_fr_util + 1e-9);
    }
}

/* ---- the still rule: a compass freeze with no turn and no gyro ---------------------------- */

static uint64_t g_crng = 0x9E3779B97F4A7C15ULL;

static double c_urand(void)
{
    g_crng ^= g_crng << 13;
    g_crng ^= g_crng >> 7;
    g_crng ^= g_crng << 17;
    return ((double)(g_crng >> 11) + 0.5) / 9007199254740992.0;
}

static double c_gauss(void)
{
    return sqrt(-2.0 * log(c_urand())) * cos(2.0 * PI * c_urand());
}

/// The app on vessel v at 2 Hz (lockstep), DP at its position (tanker) or IDLE (ROV), fed a
/// compass of noise sigma_deg quantised to q_deg (0: not quantised) on a heading drifting by
/// +-0.2 deg over 10 min, for `hours`; frozen at `freeze_s` (< 0: never). Returns the time
/// from the freeze to the alarm (-1: none); *early = alarms raised before the freeze;
/// *rep = the fraction of fresh values equal to the previous one (before the freeze).
static double compass_run(const hf_vessel_t *v, bool dp, double sigma_deg, double q_deg,
                          double hours, double freeze_s, int *early, double *rep)
{
    assert_int_equal(hf_ctlapp_init(&g_app, v, 0.5), HF_OK);
    if (dp) {
        rx(HF_BRIDGE_RX_SETPOINT,
           tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, NAN, NAN, NAN, NAN));
    }
    const int64_t n = (int64_t)(hours * 7200.0);
    double psi_frozen = NAN, prev = NAN, t_det = -1.0;
    long same = 0, pairs = 0;
    *early = 0;
    for (int64_t k = 0; k < n; ++k) {
        const double t = 0.5 * (double)k;
        double psi_deg = 180.0 + 0.2 * sin(2.0 * PI * t / 600.0) + sigma_deg * c_gauss();
        if (q_deg > 0.0) {
            psi_deg = q_deg * floor(psi_deg / q_deg + 0.5);
        }
        double psi = psi_deg * PI / 180.0;
        if (freeze_s >= 0.0 && t >= freeze_s) {
            if (isnan(psi_frozen)) {
                psi_frozen = prev;
            }
            psi = psi_frozen;
        } else {
            pairs += k > 0;
            same += k > 0 && psi == prev;
        }
        prev = psi;
        meas_tick(k, 120.0, 0.0, psi);
        const bool alarm = (g_st.alarms & HOLDFAST_CONTROLLER_STATUS_T_ALARM_HEADING_FROZEN) != 0;
        if (alarm && (freeze_s < 0.0 || t < freeze_s)) {
            (*early)++;
        }
        if (alarm && freeze_s >= 0.0 && t >= freeze_s && t_det < 0.0) {
            t_det = t - freeze_s + 0.5; /* the first frozen sample is at freeze_s - 0.5 s */
        }
        assert_command_within_ratings_of(v);
    }
    *rep = pairs > 0 ? (double)same / (double)pairs : 0.0;
    return t_det;
}

static bool still_armed(void)
{
    const double sigma = sqrt(0.5 * g_app.hdg_d2);
    return g_app.hdg_n >= HF_CTLAPP_HEADING_STAT_MIN && sigma > 0.0 &&
           g_app.hdg_q <= HF_CTLAPP_HEADING_DITHER * sigma;
}

static void
test_ctlapp__slow_compass_freeze_without_a_gyro_caught_and_healthy_compasses_quiet(void **state)
{
    (void)state;
    int early = 0;
    double rep = 0.0;
    /* frozen at rest, no gyro: caught by the still rule within its 10 s */
    const double t1 = compass_run(&g_tanker, true, 0.05, 0.0, 0.5, 900.0, &early, &rep);
    print_message("tanker compass 0.05 deg, frozen at rest (no gyro): caught %.1f s after it "
                  "froze (still rule %u)\n",
                  t1, g_app.count.heading_still);
    assert_int_equal(early, 0);
    assert_true(t1 > 0.0 && t1 <= HF_CTLAPP_HEADING_STILL_S + 0.5);
    assert_true(g_app.count.heading_still == 1U);
    assert_true(g_st.dead_reckoning_s == 0.0); /* the position still fused */
    const double t2 = compass_run(&g_tanker, true, 0.05, 0.01, 0.5, 900.0, &early, &rep);
    print_message("tanker compass 0.05 deg quantised to 0.01 deg, frozen at rest: caught %.1f s "
                  "after it froze\n",
                  t2);
    assert_int_equal(early, 0);
    assert_true(t2 > 0.0 && t2 <= HF_CTLAPP_HEADING_STILL_S + 0.5);
    const double t3 = compass_run(&g_rov, false, 0.5, 0.1, 0.5, 900.0, &early, &rep);
    print_message("ROV compass 0.5 deg quantised to 0.1 deg, frozen at rest: caught %.1f s after "
                  "it froze\n",
                  t3);
    assert_int_equal(early, 0);
    assert_true(t3 > 0.0 && t3 <= HF_CTLAPP_HEADING_STILL_S + 0.5);

    /* 4 h of healthy compasses: nothing raised; a compass coarser than its noise disarms it */
    static const struct {
        const char *name;
        bool rov;
        double sigma, q;
        bool armed;
    } cases[] = {
        {"tanker 0.05 deg, not quantised", false, 0.05, 0.0, true},
        {"tanker 0.05 deg, quantised to 0.01 deg", false, 0.05, 0.01, true},
        {"tanker 0.05 deg, quantised to 0.1 deg", false, 0.05, 0.1, false},
        {"tanker 0.01 deg, quantised to 0.1 deg", false, 0.01, 0.1, false},
        {"ROV 0.5 deg, quantised to 0.1 deg", true, 0.5, 0.1, true},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        const double t = compass_run(cases[c].rov ? &g_rov : &g_tanker, !cases[c].rov,
                                     cases[c].sigma, cases[c].q, 4.0, -1.0, &early, &rep);
        print_message("4 h healthy, %-40s: %d alarms, still rule %s, repeats %.4f of the "
                      "samples, resolution seen %.4f deg, noise seen %.4f deg\n",
                      cases[c].name, early, still_armed() ? "armed" : "disarmed", rep,
                      g_app.hdg_q * 180.0 / PI, sqrt(0.5 * g_app.hdg_d2) * 180.0 / PI);
        assert_true(t < 0.0);
        assert_int_equal(early, 0);
        assert_int_equal(g_app.count.heading_still, 0);
        assert_int_equal(g_st.n_meas_rejected[HOLDFAST_CONTROLLER_STATUS_T_REJ_HEADING_FROZEN], 0);
        assert_true(still_armed() == cases[c].armed);
    }
}

/// The mission kept across a restart (hf_ctlapp_state_*, docs/safety.md section 6): the DP
/// target and the TRACK list survive encode -> a fresh app -> restore, bit for bit, and are
/// applied with the operating-limit checks; a damaged, foreign, stale record is ignored.
static void test_ctlapp__mission_kept_across_a_restart_with_a_validity_check(void **state)
{
    (void)state;
    static uint8_t rec[HF_CTLAPP_STATE_BYTES], bad[HF_CTLAPP_STATE_BYTES];
    const int64_t now = T0_US;
    /* DP: the accepted target (given with a NaN heading: resolved to the present one) */
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    assert_true(hf_ctlapp_state_due(&g_app, now));
    rx(HF_BRIDGE_RX_SETPOINT, tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 5.0, -3.0, NAN, NAN));
    for (int64_t k = 0; k < 20; ++k) {
        meas_tick(k, 120.0, 0.0, PI - 0.01);
    }
    assert_int_equal(g_app.mode, HF_BRIDGE_MODE_DP);
    const double tgt[3] = {(double)g_app.target[0], (double)g_app.target[1],
                           (double)g_app.target[2]};
    const uint32_t gen = g_app.mission_gen;
    assert_true(gen > 0U);
    const size_t n = hf_ctlapp_state_encode(&g_app, now, rec, sizeof rec);
    assert_true(n > 0U && n <= HF_CTLAPP_STATE_BYTES);
    /* the restarted controller: IDLE until the record is read, then DP on the same target */
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    assert_int_equal(hf_ctlapp_state_restore(&g_app, rec, n, now + 30000000), 0);
    assert_int_equal(g_app.mode, HF_BRIDGE_MODE_IDLE); /* applied once the position is known */
    /* until then its record is the one kept (a save now rewrites the same bytes) */
    assert_int_equal(hf_ctlapp_state_encode(&g_app, now + 30000000, bad, sizeof bad), n);
    assert_memory_equal(bad, rec, n);
    meas_tick(100, 120.3, 0.2, PI - 0.012);
    assert_int_equal(g_app.mode, HF_BRIDGE_MODE_DP);
    assert_true((double)g_app.target[0] == tgt[0] && (double)g_app.target[1] == tgt[1] &&
                (double)g_app.target[2] == tgt[2]);
    assert_true(g_cmd.mode == HOLDFAST_THRUSTER_COMMAND_T_MODE_DP);
    print_message("DP target (%.3f, %.3f, %.4f) kept across a restart 30 s later (record %zu "
                  "bytes)\n",
                  tgt[0], tgt[1], tgt[2], n);
    /* damaged, another vessel's, stale, from the future: ignored, IDLE as without a file */
    for (size_t i = 0; i < n; i += 7) {
        memcpy(bad, rec, n);
        bad[i] ^= 0x10;
        assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
        assert_int_equal(hf_ctlapp_state_restore(&g_app, bad, n, now), -EBADMSG);
        assert_int_equal(g_app.pending, 0);
    }
    assert_int_equal(hf_ctlapp_state_restore(&g_app, rec, n - 1, now), -EBADMSG);
    assert_int_equal(
        hf_ctlapp_state_restore(&g_app, rec, n,
                                now + (int64_t)(HF_CTLAPP_STATE_MAX_AGE_S * 1e6) + 1000000),
        -ESTALE);
    assert_int_equal(hf_ctlapp_state_restore(&g_app, rec, n, now - 5000000), -ESTALE);
    assert_int_equal(g_app.pending, 0);
    assert_int_equal(hf_ctlapp_init(&g_app, &g_rov, 0.5), HF_OK);
    assert_int_equal(hf_ctlapp_state_restore(&g_app, rec, n, now), -EXDEV);
    /* a target the vessel is now far from (3.6 km away: beyond max(10 L, 200 m)): refused */
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    assert_int_equal(hf_ctlapp_state_restore(&g_app, rec, n, now), 0);
    meas_tick(0, 3720.0, 0.0, PI);
    assert_int_equal(g_app.mode, HF_BRIDGE_MODE_IDLE);
    assert_int_equal(g_st.refusal, HOLDFAST_CONTROLLER_STATUS_T_REFUSE_DISTANCE);
    /* IDLE: nothing to restore */
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    const size_t ni = hf_ctlapp_state_encode(&g_app, now, bad, sizeof bad);
    assert_int_equal(hf_ctlapp_state_restore(&g_app, bad, ni, now), 1);

    /* TRACK: the list from the waypoint being approached */
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    const double nn[3] = {0.0, -200.0, -200.0}, ee[3] = {50.0, 50.0, 250.0};
    rx(HF_BRIDGE_RX_WAYPOINTS, tm_waypoints(g_buf, 3, nn, ee));
    rx(HF_BRIDGE_RX_SETPOINT,
       tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_TRACK, NAN, NAN, NAN, NAN));
    meas_tick(0, 120.0, 0.0, PI);
    assert_int_equal(g_app.mode, HF_BRIDGE_MODE_TRACK);
    /* as if the guidance had passed the first waypoint (the record takes the leg from the
     * core's status) */
    g_app.out.st.ref.leg = 1U;
    const uint32_t leg = g_app.out.st.ref.leg;
    const size_t nt = hf_ctlapp_state_encode(&g_app, now, rec, sizeof rec);
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    assert_int_equal(hf_ctlapp_state_restore(&g_app, rec, nt, now + 5000000), 0);
    assert_int_equal(g_app.track.n, 3);
    assert_int_equal(g_app.track.start, leg);
    assert_true((double)g_app.track.north_m[2] == -200.0 && (double)g_app.track.east_m[2] == 250.0);
    meas_tick(10, 120.0, 0.0, PI);
    assert_int_equal(g_app.mode, HF_BRIDGE_MODE_TRACK);
    print_message("TRACK kept across a restart: 3 waypoints, resumed at waypoint %u\n", leg);

    /* the file: written atomically (path.tmp, then rename), read back; none: -ENOENT */
    char dir[] = "/tmp/hf_state_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[64], tmp[72];
    snprintf(path, sizeof path, "%s/mission", dir);
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    assert_int_equal(hf_ctlapp_state_load(&g_app, path, now), -ENOENT);
    assert_int_equal(hf_ctlapp_state_save(&g_app, path, now), 0);
    assert_int_equal(access(tmp, F_OK), -1);
    assert_false(hf_ctlapp_state_due(&g_app, now + 1000000));
    assert_true(hf_ctlapp_state_due(&g_app, now + (int64_t)(HF_CTLAPP_STATE_REFRESH_S * 1e6)));
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    assert_int_equal(hf_ctlapp_state_load(&g_app, path, now + 1000000), 0);
    meas_tick(20, 120.0, 0.0, PI);
    assert_int_equal(g_app.mode, HF_BRIDGE_MODE_TRACK);
    assert_true(hf_ctlapp_state_due(&g_app, now + 2000000)); /* the mission was applied: new gen */
    assert_int_equal(unlink(path), 0);
    assert_int_equal(rmdir(dir), 0);
}

/// A drive that announces FAULT_ANGLE_STUCK: its azimuth is used at the reported angle from the
/// next tick (no detection time), within its rating; freed when the drive no longer says so.
static void test_ctlapp__announced_stuck_angle_is_used_at_once_and_freed_when_cleared(void **state)
{
    (void)state;
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    rx(HF_BRIDGE_RX_SETPOINT, tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 0.0, 8.0, PI, NAN));
    int32_t flags[HF_MAX_THRUSTERS] = {0};
    holdfast_thruster_feedback_t f;
    const int no4 = 3;
    const double stuck = 1.2;
    double max_thrust = 0.0;
    for (int64_t k = 0; k < 120; ++k) {
        const bool on = k >= 20 && k < 80;
        memset(&f, 0, sizeof f);
        f.n_thrusters = (int32_t)g_tanker.n_thrusters;
        for (int i = 0; i < f.n_thrusters; ++i) {
            f.rpm[i] = g_cmd.rpm[i];
            f.thrust_N[i] = g_cmd.thrust_N[i];
            f.angle_rad[i] = g_cmd.angle_rad[i];
            flags[i] = 0;
        }
        if (on) {
            f.angle_rad[no4] = stuck;
            flags[no4] = HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_ANGLE_STUCK;
        }
        for (int i = 0; i < f.n_thrusters; ++i) {
            f.fault_flags[i] = flags[i];
        }
        rx(HF_BRIDGE_RX_FEEDBACK, holdfast_thruster_feedback_t_encode(g_buf, 0, TM_BUF, &f));
        meas_tick(k, 120.0, 0.0, PI);
        assert_command_within_ratings();
        if (k == 20) {
            assert_true(g_app.fixed_mask == (hf_mask_t)(1U << no4)); /* in this very tick */
        }
        if (on) {
            assert_true((g_cmd.enabled_mask & (1 << no4)) != 0);
            assert_true(fabs(g_cmd.angle_rad[no4] - stuck) < 1e-12);
            max_thrust = fmax(max_thrust, fabs(g_cmd.thrust_N[no4]));
        }
        if (k == 80) {
            assert_true(g_app.fixed_mask == 0U);
        }
    }
    print_message("announced stuck angle: No.4 used at %.2f rad at once, up to %.0f kN; freed "
                  "when the announcement cleared\n",
                  stuck, max_thrust * 1e-3);
    assert_true(max_thrust > 1e3);
    assert_int_equal(g_app.count.thr_faults, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ctlapp__idle_until_a_set_point_then_dp),
        cmocka_unit_test(test_ctlapp__lockstep_learns_the_period_and_answers_each_seq),
        cmocka_unit_test(test_ctlapp__lockstep_survives_a_long_wall_clock_pause),
        cmocka_unit_test(test_ctlapp__refused_set_point_is_counted_and_the_previous_kept),
        cmocka_unit_test(test_ctlapp__failed_thruster_gets_zero_thrust_in_the_same_tick),
        cmocka_unit_test(test_ctlapp__nan_measurement_is_counted_and_not_fused),
        cmocka_unit_test(test_ctlapp__track_needs_waypoints_within_the_limits),
        cmocka_unit_test(test_ctlapp__closed_loop_commands_stay_within_ratings),
        cmocka_unit_test(test_ctlapp__bad_measurements_rejected_per_reason_and_never_fused),
        cmocka_unit_test(
            test_ctlapp__mission_flood_rate_limited_and_bad_missions_refused_with_reason),
        cmocka_unit_test(test_ctlapp__position_loss_dead_reckons_then_the_safe_behaviour),
        cmocka_unit_test(test_ctlapp__frozen_compass_in_a_turn_is_taken_out),
        cmocka_unit_test(
            test_ctlapp__slow_compass_freeze_without_a_gyro_caught_and_healthy_compasses_quiet),
        cmocka_unit_test(test_ctlapp__thruster_faults_found_from_feedback_and_reallocated),
        cmocka_unit_test(test_ctlapp__mission_kept_across_a_restart_with_a_validity_check),
        cmocka_unit_test(test_ctlapp__announced_stuck_angle_is_used_at_once_and_freed_when_cleared),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
