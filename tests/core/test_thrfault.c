/// @file test_thrfault.c
/// Thruster fault detection from feedback (hf_thrfault.h) against a drive model written here
/// independently (the plant's: shaft speed ramped at its acceleration limit, thrust a first-order
/// lag of k n|n| with the drive's time constant, the angle slewed at its rate), driven by
/// commands shaped as the controller's rate limiter shapes them. Every fault kind is injected
/// into the [DP-tanker] thrusters (a bow tunnel: 300 kN, tau 2 s; an aft azimuth: 350 kN,
/// tau 3 s, 9 deg/s) at 2 Hz; the detection time is printed and bounded; hours of healthy
/// operation with noisy feedback declare nothing.
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hf_thrfault.h"

#define PI_D 3.14159265358979323846
#define DEG  (PI_D / 180.0)
#define DT   0.5

typedef enum { F_NONE, F_STOP, F_STUCK_ANGLE, F_DERATE, F_STUCK_CMD, F_FROZEN } fault_t;

typedef struct {
    double n, thrust, angle;   /* drive state: rev/s, N, rad */
    double fb[3];              /* reported rpm, angle, thrust */
    double n_cmd, angle_cmd;   /* the controller's (rate-limited) command */
    double n_held, angle_hold; /* stuck command / stuck angle */
    fault_t fault;
} drive_t;

static hf_vessel_t g_v;
static uint64_t g_rng = 88172645463325252ULL;

static double urand(void)
{
    g_rng ^= g_rng << 13;
    g_rng ^= g_rng >> 7;
    g_rng ^= g_rng << 17;
    return (double)(g_rng >> 11) / 9007199254740992.0;
}

static int setup(void **state)
{
    (void)state;
    memset(&g_v, 0, sizeof g_v);
    g_v.n_thrusters = 2;
    hf_thruster_cfg_t *t = &g_v.thr[0]; /* No.1 bow tunnel */
    t->type = HF_THR_TUNNEL;
    t->max_fwd_N = (hf_real_t)(300e3);
    t->max_rev_N = (hf_real_t)(300e3);
    t->k_thrust_N_s2 = (hf_real_t)(2.45e4);
    t->speed_rate_rps_s = (hf_real_t)(20.0 / 60.0);
    t->time_const_s = (hf_real_t)(2.0);
    t = &g_v.thr[1]; /* No.4 aft azimuth */
    t->type = HF_THR_AZIMUTH;
    t->max_fwd_N = (hf_real_t)(350e3);
    t->max_rev_N = (hf_real_t)(210e3);
    t->k_thrust_N_s2 = (hf_real_t)(3.9e4);
    t->angle_min_rad = (hf_real_t)(-PI_D);
    t->angle_max_rad = (hf_real_t)(PI_D);
    t->angle_rate_rad_s = (hf_real_t)(9.0 * DEG);
    t->speed_rate_rps_s = (hf_real_t)(15.0 / 60.0);
    t->time_const_s = (hf_real_t)(3.0);
    return 0;
}

static double clampd(double x, double lo, double hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

static double wrapd(double a)
{
    return a - 2.0 * PI_D * floor((a + PI_D) / (2.0 * PI_D));
}

/* The controller's side: move the command toward a target thrust / angle within the rates. */
static void command_toward(drive_t *d, const hf_thruster_cfg_t *t, double thrust_N,
                           double angle_rad)
{
    const double k = (double)t->k_thrust_N_s2;
    const double n_t = thrust_N >= 0.0 ? sqrt(thrust_N / k) : -sqrt(-thrust_N / k);
    const double dn = (double)t->speed_rate_rps_s * DT;
    d->n_cmd += clampd(n_t - d->n_cmd, -dn, dn);
    if (t->type == HF_THR_AZIMUTH) {
        const double da = (double)t->angle_rate_rad_s * DT;
        d->angle_cmd = wrapd(d->angle_cmd + clampd(wrapd(angle_rad - d->angle_cmd), -da, da));
    }
}

static double cmd_thrust(const drive_t *d, const hf_thruster_cfg_t *t)
{
    return (double)t->k_thrust_N_s2 * d->n_cmd * fabs(d->n_cmd);
}

/* The drive over one tick (10 substeps), then its report (with 0.3 % noise unless frozen). */
static void drive_step(drive_t *d, const hf_thruster_cfg_t *t, double noise)
{
    const double k = (double)t->k_thrust_N_s2;
    const double h = DT / 10.0;
    double target = d->fault == F_STUCK_CMD ? d->n_held : d->n_cmd;
    if (d->fault == F_STOP) {
        target = 0.0;
    }
    for (int s = 0; s < 10; ++s) {
        const double dn = (double)t->speed_rate_rps_s * h;
        d->n += clampd(target - d->n, -dn, dn);
        double ts = k * d->n * fabs(d->n);
        const double f = d->fault == F_DERATE ? 0.2 : 1.0;
        ts = clampd(ts, -(double)t->max_rev_N * f, (double)t->max_fwd_N * f);
        if (d->fault == F_STOP) {
            ts = 0.0;
        }
        d->thrust += (ts - d->thrust) * (1.0 - exp(-h / (double)t->time_const_s));
        if (t->type == HF_THR_AZIMUTH && d->fault != F_STUCK_ANGLE) {
            const double da = (double)t->angle_rate_rad_s * h;
            d->angle = wrapd(d->angle + clampd(wrapd(d->angle_cmd - d->angle), -da, da));
        }
    }
    if (d->fault == F_FROZEN) {
        return; /* the report keeps its last values */
    }
    const double rating = fmax((double)t->max_fwd_N, (double)t->max_rev_N);
    d->fb[0] = 60.0 * d->n + noise * (urand() - 0.5) * 2.0;
    d->fb[1] = d->angle + noise * 0.01 * (urand() - 0.5);
    d->fb[2] = d->thrust + noise * 0.003 * rating * (urand() - 0.5) * 2.0;
}

/// The detector's tick: the previous command (as sent) and the newest report.
static void detect_tick(hf_thrfault_t *tf, drive_t d[2], const double sent_thrust[2],
                        const double sent_angle[2])
{
    hf_thrfault_input_t in;
    memset(&in, 0, sizeof in);
    for (int i = 0; i < 2; ++i) {
        in.cmd_thrust_N[i] = (hf_real_t)sent_thrust[i];
        in.cmd_angle_rad[i] = (hf_real_t)sent_angle[i];
        in.fb_rpm[i] = (hf_real_t)d[i].fb[0];
        in.fb_angle_rad[i] = (hf_real_t)d[i].fb[1];
        in.fb_thrust_N[i] = (hf_real_t)d[i].fb[2];
    }
    in.fb_new = true;
    in.active = 0x3U & tf->ok;
    (void)hf_thrfault_step(tf, &in);
}

/// A DP-like command: slowly varying thrust targets (between -60 % and +60 % of the rating)
/// and an azimuth angle wandering over +-90 deg.
static void dp_targets(long k, double thr[2], double *ang)
{
    const double t = (double)k * DT;
    thr[0] = 180e3 * sin(t / 40.0) + 30e3 * sin(t / 7.0);
    thr[1] = 120e3 + 80e3 * sin(t / 55.0);
    *ang = 90.0 * DEG * sin(t / 90.0);
}

/// Run healthy for `warm` ticks, inject `f` into thruster `which` (after `hold` ticks with a
/// target that makes the fault show), and return the detection time after the injection, s
/// (-1 if not detected within 120 s). *kind gets the fault bits.
static double run_fault(fault_t f, int which, long warm, uint8_t *kind, bool *false_alarm)
{
    hf_thrfault_t tf;
    hf_thrfault_config_t c;
    assert_int_equal(hf_thrfault_config_default(&c), HF_OK);
    assert_int_equal(hf_thrfault_init(&tf, &g_v, &c, (hf_real_t)(DT)), HF_OK);
    static drive_t d[2];
    memset(d, 0, sizeof d);
    double sent_t[2] = {0.0, 0.0}, sent_a[2] = {0.0, 0.0};
    *false_alarm = false;
    for (long k = 0; k < warm + 240; ++k) {
        double thr[2], ang;
        dp_targets(k, thr, &ang);
        if (k >= warm) {
            /* after the injection the command keeps asking for work the fault cannot give */
            thr[which] = f == F_STUCK_CMD ? -150e3 : 200e3;
            ang = f == F_STUCK_ANGLE ? d[1].angle_hold + 90.0 * DEG : ang;
            if (f == F_FROZEN) {
                thr[which] = 200e3 * sin((double)(k - warm) * DT / 5.0);
            }
        }
        if (k == warm) {
            d[which].fault = f;
            d[which].n_held = d[which].n_cmd;
            d[which].angle_hold = d[which].angle;
        }
        for (int i = 0; i < 2; ++i) {
            const double a_target = i == 1 ? ang : 0.0;
            command_toward(&d[i], &g_v.thr[i], ((tf.ok >> i) & 1U) ? thr[i] : 0.0, a_target);
            sent_t[i] = ((tf.ok >> i) & 1U) ? cmd_thrust(&d[i], &g_v.thr[i]) : 0.0;
            sent_a[i] = d[i].angle_cmd;
            drive_step(&d[i], &g_v.thr[i], 1.0);
        }
        detect_tick(&tf, d, sent_t, sent_a);
        if (k < warm && tf.ok != 0x3U) {
            *false_alarm = true;
        }
        if (k >= warm && ((tf.ok >> which) & 1U) == 0U) {
            *kind = tf.fault[which];
            /* the other one is never blamed */
            assert_int_equal(tf.fault[1 - which], 0);
            return (double)(k - warm + 1) * DT;
        }
    }
    *kind = 0;
    return -1.0;
}

static void test_thrfault__healthy_drives_raise_nothing_in_hours(void **state)
{
    (void)state;
    uint8_t kind = 0;
    bool fa = false;
    /* 4 h of DP-like commands with noisy feedback, then no fault injected at all */
    const double t = run_fault(F_NONE, 0, 28800, &kind, &fa);
    assert_false(fa);
    assert_true(t < 0.0);
}

static void check_kind(fault_t f, int which, uint8_t want, double max_s, const char *label)
{
    uint8_t kind = 0;
    bool fa = false;
    const double t = run_fault(f, which, 600, &kind, &fa);
    printf("%-46s detected after %5.1f s (kind bits 0x%x)\n", label, t, kind);
    assert_false(fa);
    assert_true(t > 0.0);
    assert_true(t <= max_s);
    assert_int_equal(kind, want);
}

static void test_thrfault__stopped_drive_detected(void **state)
{
    (void)state;
    check_kind(F_STOP, 0, HF_THRFAULT_STOPPED, 8.0, "stopped (tunnel tripped, shaft coasts down)");
    check_kind(F_STOP, 1, HF_THRFAULT_STOPPED, 10.0, "stopped (azimuth tripped)");
}

static void test_thrfault__stuck_angle_detected(void **state)
{
    (void)state;
    check_kind(F_STUCK_ANGLE, 1, HF_THRFAULT_STUCK_ANGLE, 6.0,
               "stuck angle (azimuth, 90 deg asked)");
}

static void test_thrfault__not_following_detected(void **state)
{
    (void)state;
    check_kind(F_DERATE, 0, HF_THRFAULT_NOT_FOLLOWING, 10.0,
               "not following (tunnel derated to 20 %)");
    check_kind(F_STUCK_CMD, 1, HF_THRFAULT_NOT_FOLLOWING, 20.0,
               "not following (azimuth keeps an old command)");
}

static void test_thrfault__frozen_feedback_detected(void **state)
{
    (void)state;
    check_kind(F_FROZEN, 0, HF_THRFAULT_FEEDBACK_FROZEN, 8.0, "feedback frozen (tunnel)");
    check_kind(F_FROZEN, 1, HF_THRFAULT_FEEDBACK_FROZEN, 8.0, "feedback frozen (azimuth)");
}

static void test_thrfault__latched_until_cleared_and_bad_input_refused(void **state)
{
    (void)state;
    hf_thrfault_t tf;
    hf_thrfault_config_t c;
    assert_int_equal(hf_thrfault_config_default(&c), HF_OK);
    assert_int_equal(hf_thrfault_init(&tf, &g_v, &c, (hf_real_t)(0.0)), HF_E_ARG);
    assert_int_equal(hf_thrfault_init(&tf, &g_v, &c, (hf_real_t)(NAN)), HF_E_ARG);
    assert_int_equal(hf_thrfault_init(NULL, &g_v, &c, (hf_real_t)(DT)), HF_E_ARG);
    hf_thrfault_config_t bad = c;
    bad.follow_frac = (hf_real_t)(-1.0);
    assert_int_equal(hf_thrfault_init(&tf, &g_v, &bad, (hf_real_t)(DT)), HF_E_ARG);
    assert_false(tf.configured);
    assert_true(hf_thrfault_step(&tf, NULL) == 0xffffffffU); /* unconfigured: all ok */
    assert_int_equal(hf_thrfault_init(&tf, &g_v, &c, (hf_real_t)(DT)), HF_OK);
    /* commanded 200 kN, the report says nothing moves: a stop; it stays latched while the
     * report recovers, until cleared */
    hf_thrfault_input_t in;
    memset(&in, 0, sizeof in);
    in.cmd_thrust_N[0] = (hf_real_t)(200e3);
    in.fb_new = true;
    in.active = 0x3U;
    for (int k = 0; k < 40; ++k) {
        in.fb_rpm[1] = (hf_real_t)(k); /* thruster 1: idle but alive */
        (void)hf_thrfault_step(&tf, &in);
    }
    assert_int_equal(tf.ok, 0x2U);
    assert_int_equal(tf.fault[0], HF_THRFAULT_STOPPED);
    in.fb_thrust_N[0] = (hf_real_t)(200e3);
    in.fb_rpm[0] = (hf_real_t)(60.0 * 2.86);
    for (int k = 0; k < 10; ++k) {
        (void)hf_thrfault_step(&tf, &in);
    }
    assert_int_equal(tf.ok, 0x2U);
    hf_thrfault_clear(&tf, 0);
    hf_thrfault_clear(&tf, 99); /* out of range: nothing */
    assert_int_equal(tf.ok, 0x3U);
    /* non-finite reports are not judged, non-finite commands count as zero */
    in.fb_thrust_N[0] = (hf_real_t)(NAN);
    in.cmd_thrust_N[1] = (hf_real_t)(INFINITY);
    for (int k = 0; k < 40; ++k) {
        (void)hf_thrfault_step(&tf, &in);
    }
    assert_int_equal(tf.ok, 0x3U);
    assert_true(isfinite((double)tf.expected_N[1]) && tf.expected_N[1] == (hf_real_t)(0.0));
}

static void test_thrfault__a_drive_running_down_at_a_restart_is_not_a_fault(void **state)
{
    (void)state;
    /* A restarted controller: the drives still turn at 80 % speed from the old one (the
     * plant's command timeout ramps them down) and the azimuth points where the old one left
     * it; the new commands start from zero (speed and angle) and ramp up to a third of the
     * rating. The model starts from the first report: nothing is declared. */
    hf_thrfault_t tf;
    hf_thrfault_config_t c;
    assert_int_equal(hf_thrfault_config_default(&c), HF_OK);
    assert_int_equal(hf_thrfault_init(&tf, &g_v, &c, (hf_real_t)(DT)), HF_OK);
    static drive_t d[2];
    memset(d, 0, sizeof d);
    for (int i = 0; i < 2; ++i) {
        const hf_thruster_cfg_t *t = &g_v.thr[i];
        d[i].n = 0.8 * sqrt((double)t->max_fwd_N / (double)t->k_thrust_N_s2);
        d[i].thrust = (double)t->k_thrust_N_s2 * d[i].n * d[i].n;
        d[i].fb[0] = 60.0 * d[i].n;
        d[i].fb[2] = d[i].thrust;
    }
    d[1].angle = d[1].fb[1] = 1.5; /* the azimuth left at 86 deg; the new commands start at 0 */
    double sent_t[2] = {0.0, 0.0}, sent_a[2] = {0.0, 0.0};
    for (long k = 0; k < 600; ++k) {
        detect_tick(&tf, d, sent_t, sent_a);
        for (int i = 0; i < 2; ++i) {
            command_toward(&d[i], &g_v.thr[i], 0.33 * (double)g_v.thr[i].max_fwd_N, 0.0);
            sent_t[i] = cmd_thrust(&d[i], &g_v.thr[i]);
            sent_a[i] = d[i].angle_cmd;
            drive_step(&d[i], &g_v.thr[i], 1.0);
        }
    }
    assert_int_equal(tf.n_detected, 0);
    assert_int_equal(tf.ok, 0x3U);
}

/// A stuck azimuth used at its angle (the controller commands it there, with thrust): its only
/// fault stays STUCK_ANGLE (in stuck_only) through an hour of DP-like thrust with noisy
/// feedback, its angle is no longer judged, its thrust still is: when it then stops, STOPPED
/// is added and it leaves stuck_only.
static void test_thrfault__stuck_azimuth_in_use_is_still_judged_for_thrust(void **state)
{
    (void)state;
    hf_thrfault_t tf;
    hf_thrfault_config_t c;
    assert_int_equal(hf_thrfault_config_default(&c), HF_OK);
    assert_int_equal(hf_thrfault_init(&tf, &g_v, &c, (hf_real_t)(DT)), HF_OK);
    static drive_t d[2];
    memset(d, 0, sizeof d);
    double sent_t[2] = {0.0, 0.0}, sent_a[2] = {0.0, 0.0};
    const long warm = 600, used = 7200, stop_at = warm + 120 + used;
    long detected = -1, stopped = -1;
    for (long k = 0; k < stop_at + 120; ++k) {
        double thr[2], ang;
        dp_targets(k, thr, &ang);
        if (k == warm) {
            d[1].fault = F_STUCK_ANGLE;
            d[1].angle_hold = d[1].angle;
        }
        if (k >= warm && detected < 0) {
            ang = d[1].angle_hold + 90.0 * DEG;
        }
        const bool fixed = ((tf.stuck_only >> 1) & 1U) != 0U;
        if (fixed) {
            ang = d[1].fb[1];                            /* used at the angle it reports */
            thr[1] = 150e3 * sin((double)k * DT / 30.0); /* forward and reverse */
        }
        if (k == stop_at) {
            d[1].fault = F_STOP;
        }
        const hf_thr_mask_t usable = tf.ok | tf.stuck_only;
        for (int i = 0; i < 2; ++i) {
            const double a_target = i == 1 ? ang : 0.0;
            command_toward(&d[i], &g_v.thr[i], ((usable >> i) & 1U) ? thr[i] : 0.0, a_target);
            if (i == 1 && fixed) {
                d[1].angle_cmd = ang; /* a fixed angle is commanded where it is */
            }
            sent_t[i] = ((usable >> i) & 1U) ? cmd_thrust(&d[i], &g_v.thr[i]) : 0.0;
            sent_a[i] = d[i].angle_cmd;
            drive_step(&d[i], &g_v.thr[i], 1.0);
        }
        hf_thrfault_input_t in;
        memset(&in, 0, sizeof in);
        for (int i = 0; i < 2; ++i) {
            in.cmd_thrust_N[i] = (hf_real_t)sent_t[i];
            in.cmd_angle_rad[i] = (hf_real_t)sent_a[i];
            in.fb_rpm[i] = (hf_real_t)d[i].fb[0];
            in.fb_angle_rad[i] = (hf_real_t)d[i].fb[1];
            in.fb_thrust_N[i] = (hf_real_t)d[i].fb[2];
        }
        in.fb_new = true;
        in.active = 0x3U & usable;
        (void)hf_thrfault_step(&tf, &in);
        assert_int_equal(tf.fault[0], 0);
        if (detected < 0 && tf.fault[1] != 0) {
            detected = k;
            assert_int_equal(tf.fault[1], HF_THRFAULT_STUCK_ANGLE);
        }
        if (detected >= 0 && k < stop_at) {
            assert_int_equal(tf.fault[1], HF_THRFAULT_STUCK_ANGLE);
            assert_int_equal(tf.stuck_only, 1U << 1);
        }
        if (k >= stop_at && stopped < 0 && (tf.fault[1] & HF_THRFAULT_STOPPED) != 0) {
            stopped = k;
        }
    }
    assert_true(detected > 0 && stopped > 0);
    printf("stuck azimuth in use at its angle: stuck found after %.1f s, then %.0f s of use "
           "with no further fault; stopped found %.1f s after it stopped\n",
           (double)(detected - warm + 1) * DT, (double)(stop_at - detected) * DT,
           (double)(stopped - stop_at + 1) * DT);
    assert_true((double)(stopped - stop_at + 1) * DT <= 10.0);
    assert_int_equal(tf.stuck_only, 0U);
    assert_int_equal(tf.ok & 2U, 0U);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_thrfault__healthy_drives_raise_nothing_in_hours),
        cmocka_unit_test(test_thrfault__stopped_drive_detected),
        cmocka_unit_test(test_thrfault__stuck_angle_detected),
        cmocka_unit_test(test_thrfault__stuck_azimuth_in_use_is_still_judged_for_thrust),
        cmocka_unit_test(test_thrfault__not_following_detected),
        cmocka_unit_test(test_thrfault__frozen_feedback_detected),
        cmocka_unit_test(test_thrfault__latched_until_cleared_and_bad_input_refused),
        cmocka_unit_test(test_thrfault__a_drive_running_down_at_a_restart_is_not_a_fault),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
