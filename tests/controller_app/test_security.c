/// @file test_security.c
/// The defaults that limit what an unauthenticated LCM peer can do (docs/security.md):
///  - the default LCM URL is UDP multicast in the administratively scoped range with ttl=0
///    (hf-controller and hf-plant both use HF_LCM_DEFAULT_URL when no --lcm-url / LCM_DEFAULT_URL
///    is given): no packet leaves the machine;
///  - the channel allow-list: hf-controller subscribes to its four channels by exact name;
///    traffic on any other channel (near-miss names, regex-looking names, the plant's and the
///    controller's own output channels) never reaches it (the real LCM library, memq://);
///  - whatever a peer sends on those four channels (well-formed messages with arbitrary values:
///    NaN, infinities, huge, negative, random fault flags and angles, floods of set points), the
///    commands stay finite and within every thruster's rating without the final clamp having to
///    act, and the loop keeps ticking.
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hf_controller_app.h"
#include "hf_lcm_bridge.h"
#include "hf_lcm_channels.h"
#include "hf_vessel_load.h"
#include "test_msgs.h"

#define PI 3.14159265358979323846

static hf_vessel_t g_tanker;
static hf_ctlapp_t g_app;
static holdfast_thruster_command_t g_cmd;
static holdfast_controller_status_t g_st;
static uint8_t g_buf[TM_BUF];

static int setup(void **state)
{
    (void)state;
    char err[256];
    return hf_vessel_load(HF_SOURCE_DIR "/config/vessels/shuttle_tanker.toml", &g_tanker, err,
                          sizeof err) == HF_PORT_OK
               ? 0
               : -1;
}

static void test_security__default_lcm_url_is_local_multicast_with_ttl_0(void **state)
{
    (void)state;
    const char *u = HF_LCM_DEFAULT_URL;
    /* udpm, an administratively scoped group (239.255.0.0/16), exactly one option: ttl=0 */
    assert_int_equal(strncmp(u, "udpm://239.255.", 15), 0);
    const char *q = strchr(u, '?');
    assert_non_null(q);
    assert_string_equal(q, "?ttl=0");
    /* what hf-controller opens when neither --lcm-url nor LCM_DEFAULT_URL is given */
    assert_int_equal(unsetenv("LCM_DEFAULT_URL"), 0);
    assert_string_equal(hf_lcm_bridge_url(NULL), HF_LCM_DEFAULT_URL);
    print_message("default LCM URL %s (hf-controller and hf-plant)\n", u);
}

static unsigned g_rx[HF_BRIDGE_RX_COUNT];
static unsigned g_rx_total;

static void count_rx(void *user, hf_bridge_rx_t chan, const void *data, size_t len)
{
    (void)user;
    (void)data;
    (void)len;
    if ((unsigned)chan < (unsigned)HF_BRIDGE_RX_COUNT) {
        g_rx[chan]++;
    }
    g_rx_total++;
}

static void test_security__only_the_four_named_channels_reach_the_controller(void **state)
{
    (void)state;
    hf_lcm_bridge_t b;
    assert_int_equal(hf_lcm_bridge_open(&b, "memq://", count_rx, NULL), 0);
    static const char *const foreign[] = {
        "HF_MEAS_",   "HF_MEASX",       "XHF_MEAS",   "hf_meas",      "HF_MEAS ",
        "HF_THR_FB2", "HF_THR",         "HF_SETPOIN", "HF_SETPOINTS", "HF_WAYPOINT",
        "HF_CMD",     "HF_STATUS",      "HF_FAULT",   "HF_TRUTH",     ".*",
        "HF_.*",      "HF_MEAS|HF_CMD", "HF_MEA.",    "(HF_MEAS)",    "HF_SETPOINT.*",
        "[A-Z_]*",    "LCM_SELF_TEST",  "X"};
    static const char *const own[] = {HF_LCM_CHAN_MEAS, HF_LCM_CHAN_FEEDBACK, HF_LCM_CHAN_SETPOINT,
                                      HF_LCM_CHAN_WAYPOINTS};
    memset(g_rx, 0, sizeof g_rx);
    g_rx_total = 0;
    const int n = tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, 1.0, 2.0, 0.5, NAN);
    const size_t nf = sizeof foreign / sizeof foreign[0];
    for (size_t i = 0; i < nf; ++i) {
        const unsigned before = g_rx_total;
        for (int rep = 0; rep < 10; ++rep) {
            assert_int_equal(lcm_publish(b.lcm, foreign[i], g_buf, (unsigned)n), 0);
        }
        while (lcm_handle_timeout(b.lcm, 0) > 0) {
        }
        if (g_rx_total != before) {
            print_message("channel \"%s\" reached the controller (%u)\n", foreign[i],
                          g_rx_total - before);
        }
    }
    for (int c = 0; c < HF_BRIDGE_RX_COUNT; ++c) {
        assert_int_equal(lcm_publish(b.lcm, own[c], g_buf, (unsigned)n), 0);
    }
    while (lcm_handle_timeout(b.lcm, 0) > 0) {
    }
    print_message("%u messages on %zu foreign channel names, 4 on the controller's: %u "
                  "delivered (%u %u %u %u)\n",
                  (unsigned)(10 * nf), nf, g_rx_total, g_rx[0], g_rx[1], g_rx[2], g_rx[3]);
    assert_int_equal(g_rx_total, HF_BRIDGE_RX_COUNT);
    for (int c = 0; c < HF_BRIDGE_RX_COUNT; ++c) {
        assert_int_equal(g_rx[c], 1);
    }
    /* LCM matches a subscription as the anchored regex ^NAME$, and a POSIX $ also matches
     * before a final newline: LCM hands "HF_MEAS\n" to the HF_MEAS subscription. The bridge
     * compares the name exactly and drops it (docs/security.md). */
    memset(g_rx, 0, sizeof g_rx);
    g_rx_total = 0;
    for (int rep = 0; rep < 10; ++rep) {
        assert_int_equal(lcm_publish(b.lcm, "HF_MEAS\n", g_buf, (unsigned)n), 0);
        assert_int_equal(lcm_publish(b.lcm, "HF_SETPOINT\n", g_buf, (unsigned)n), 0);
    }
    while (lcm_handle_timeout(b.lcm, 0) > 0) {
    }
    print_message("a name with a final newline: %u of 10 delivered as HF_MEAS, %u of 10 as "
                  "HF_SETPOINT, %u in all\n",
                  g_rx[HF_BRIDGE_RX_MEAS], g_rx[HF_BRIDGE_RX_SETPOINT], g_rx_total);
    assert_int_equal(g_rx_total, 0);
    hf_lcm_bridge_close(&b);
}

/* ---- arbitrary values in well-formed messages ---------------------------------------------- */

static uint64_t g_rng = 0x5DEECE66DULL;

static uint64_t rnd(void)
{
    g_rng ^= g_rng << 13;
    g_rng ^= g_rng >> 7;
    g_rng ^= g_rng << 17;
    return g_rng;
}

static double urand(void)
{
    return (double)(rnd() >> 11) / 9007199254740992.0;
}

/// A value a hostile peer might send: special values, huge, tiny, or plausible near `typ`.
static double anyval(double typ)
{
    switch (rnd() % 10) {
    case 0:
        return NAN;
    case 1:
        return (rnd() & 1) ? INFINITY : -INFINITY;
    case 2:
        return (rnd() & 1) ? 1e308 : -1e308;
    case 3:
        return (urand() - 0.5) * 1e9;
    case 4:
        return 0.0;
    case 5:
        return -typ;
    default:
        return typ * (1.0 + 0.5 * (urand() - 0.5)) + (urand() - 0.5) * 50.0;
    }
}

static int64_t anyint(int64_t typ)
{
    switch (rnd() % 6) {
    case 0:
        return (int64_t)(rnd() >> 1);
    case 1:
        return -(int64_t)(rnd() % 1000);
    case 2:
        return 0;
    default:
        return typ + (int64_t)(rnd() % 7) - 3;
    }
}

static void assert_within_ratings(void)
{
    assert_int_equal(g_cmd.n_thrusters, (int)g_tanker.n_thrusters);
    for (uint32_t i = 0; i < g_tanker.n_thrusters; ++i) {
        const hf_thruster_cfg_t *t = &g_tanker.thr[i];
        assert_true(isfinite(g_cmd.thrust_N[i]) && isfinite(g_cmd.rpm[i]) &&
                    isfinite(g_cmd.angle_rad[i]));
        assert_true(g_cmd.thrust_N[i] <= (double)t->max_fwd_N &&
                    g_cmd.thrust_N[i] >= -(double)t->max_rev_N);
        if (t->type == HF_THR_AZIMUTH || t->type == HF_THR_MAIN_RUDDER) {
            assert_true(g_cmd.angle_rad[i] >= (double)t->angle_min_rad &&
                        g_cmd.angle_rad[i] <= (double)t->angle_max_rad);
        }
    }
}

static void test_security__arbitrary_values_on_every_channel_never_exceed_a_rating(void **state)
{
    (void)state;
    assert_int_equal(hf_ctlapp_init(&g_app, &g_tanker, 0.5), HF_OK);
    const int64_t period = 500000;
    const int64_t ticks = 20000;
    unsigned sent = 0;
    double worst = 0.0;
    for (int64_t k = 0; k < ticks; ++k) {
        /* the plant's own measurement (the controller keeps running on it) ... */
        const double psi = PI + 0.01 * sin((double)k / 50.0);
        int n = tm_meas(g_buf, k, period, 120.0 + 0.1 * sin((double)k / 30.0), 0.0, psi, NAN,
                        TM_VALID_PH, TM_VALID_PH);
        hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_MEAS, g_buf, (size_t)n);
        /* ... and a foreign peer's well-formed messages with arbitrary values */
        const int burst = (int)(rnd() % 6);
        for (int j = 0; j < burst; ++j, ++sent) {
            switch (rnd() % 4) {
            case 0: {
                holdfast_measurement_t m;
                memset(&m, 0, sizeof m);
                m.seq = anyint(k + 1);
                m.sim_time_us = anyint((k + 1) * period);
                m.timestamp_us = anyint(1);
                m.pos_ned_m[0] = anyval(120.0);
                m.pos_ned_m[1] = anyval(0.0);
                m.heading_rad = anyval(psi);
                m.vel_body_m_s[0] = anyval(0.0);
                m.vel_body_m_s[1] = anyval(0.0);
                m.yaw_rate_rad_s = anyval(0.0);
                m.depth_m = anyval(10.0);
                m.wind_speed_m_s = anyval(10.0);
                m.wind_from_body_rad = anyval(0.0);
                m.valid = (int32_t)(rnd() & 0xff);
                m.fresh = (int32_t)(rnd() & 0xff);
                n = holdfast_measurement_t_encode(g_buf, 0, TM_BUF, &m);
                hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_MEAS, g_buf, (size_t)n);
                break;
            }
            case 1: {
                holdfast_thruster_feedback_t f;
                memset(&f, 0, sizeof f);
                f.timestamp_us = anyint(1);
                f.sim_time_us = anyint(k * period);
                f.n_thrusters =
                    (rnd() % 8) == 0 ? (int32_t)(rnd() % 40) - 4 : (int32_t)g_tanker.n_thrusters;
                for (int i = 0; i < HOLDFAST_THRUSTER_FEEDBACK_T_MAX_THRUSTERS; ++i) {
                    f.rpm[i] = anyval(60.0);
                    f.angle_rad[i] = anyval(0.5);
                    f.thrust_N[i] = anyval(1e5);
                    f.fault_flags[i] = (rnd() % 4) == 0 ? (int32_t)(rnd() & 0x7f) : 0;
                }
                n = holdfast_thruster_feedback_t_encode(g_buf, 0, TM_BUF, &f);
                if (n > 0) {
                    hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_FEEDBACK, g_buf, (size_t)n);
                }
                break;
            }
            case 2: {
                holdfast_setpoint_t s;
                memset(&s, 0, sizeof s);
                /* mostly DP / TRACK / bad modes; a stop (IDLE) now and then */
                const int8_t modes[6] = {HOLDFAST_SETPOINT_T_MODE_DP,
                                         HOLDFAST_SETPOINT_T_MODE_DP,
                                         HOLDFAST_SETPOINT_T_MODE_TRACK,
                                         (int8_t)rnd(),
                                         7,
                                         -1};
                s.mode =
                    (rnd() % 400) == 0 ? (int8_t)HOLDFAST_SETPOINT_T_MODE_IDLE : modes[rnd() % 6];
                s.pos_ned_m[0] = anyval(120.0);
                s.pos_ned_m[1] = anyval(0.0);
                s.heading_rad = anyval(PI);
                s.depth_m = anyval(0.0);
                for (int a = 0; a < 3; ++a) {
                    s.max_speed[a] = anyval(1.0);
                }
                n = holdfast_setpoint_t_encode(g_buf, 0, TM_BUF, &s);
                hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_SETPOINT, g_buf, (size_t)n);
                break;
            }
            default: {
                double north[HF_GUID_MAX_WP + 8], east[HF_GUID_MAX_WP + 8];
                const int32_t nw = (int32_t)(rnd() % (HF_GUID_MAX_WP + 8));
                for (int32_t i = 0; i < nw; ++i) {
                    north[i] = anyval(120.0 + 100.0 * i);
                    east[i] = anyval(0.0);
                }
                n = tm_waypoints(g_buf, nw, north, east);
                if (n > 0) {
                    hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_WAYPOINTS, g_buf, (size_t)n);
                }
                break;
            }
            }
        }
        hf_ctlapp_tick_in_t ti;
        memset(&ti, 0, sizeof ti);
        ti.now_us = 1 + k;
        ti.lockstep = true;
        hf_ctlapp_tick(&g_app, &ti, &g_cmd, &g_st);
        assert_within_ratings();
        for (uint32_t i = 0; i < g_tanker.n_thrusters; ++i) {
            const double r = (double)g_tanker.thr[i].max_fwd_N;
            worst = fmax(worst, fabs(g_cmd.thrust_N[i]) / r);
        }
        if (k % 100 == 0) {
            /* the operator's DP set point every 50 s (a foreign IDLE stops DP until then; it
             * may be refused by the rate limit the foreign flood uses up) */
            n = tm_setpoint(g_buf, HOLDFAST_SETPOINT_T_MODE_DP, NAN, NAN, NAN, NAN);
            hf_ctlapp_rx(&g_app, HF_BRIDGE_RX_SETPOINT, g_buf, (size_t)n);
        }
    }
    print_message("%u foreign well-formed messages with arbitrary values over %lld ticks: every "
                  "command finite and within its rating (largest %.0f %% of max_fwd), the final "
                  "clamp acted %u times, %u core ticks, %u refusals (%u by the rate limit), %u "
                  "thruster faults, %u fixed-angle settings, %u measurement-lost stops (foreign\n"
                  "measurements ahead of the plant's make its own ones 'repeated')\n",
                  sent, (long long)ticks, 100.0 * worst, g_app.count.clamped,
                  g_app.count.core_ticks, g_app.count.sp_refused + g_app.count.wp_refused,
                  g_app.count.rate_limited, g_app.count.thr_faults, g_app.count.fixed_angle_sets,
                  g_app.count.meas_lost);
    assert_int_equal(g_app.count.ticks, (uint32_t)ticks);
    assert_int_equal(g_app.count.clamped, 0);
    assert_true(g_app.count.core_ticks > 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_security__default_lcm_url_is_local_multicast_with_ttl_0),
        cmocka_unit_test(test_security__only_the_four_named_channels_reach_the_controller),
        cmocka_unit_test(test_security__arbitrary_values_on_every_channel_never_exceed_a_rating),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
