/// @file test_guidance.c
/// Guidance: DP reference model (limits, no step, heading the short way round), ROV track of
/// [ROV-Walsh] (waypoints passed, crab-wise legs within the body speed limits, heading changes
/// only at waypoints, depth per waypoint, waiting for a lagging vessel), bad input.
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hf_guidance.h"
#include "hf_math.h"

#define PI_D 3.14159265358979323846
#define DEG  (PI_D / 180.0)
#define EPS  (HF_REAL_IS_FLOAT ? 1e-4 : 1e-9)

static hf_vessel_t tanker(void)
{
    hf_vessel_t v;
    memset(&v, 0, sizeof v);
    v.length_m = HF_R(278.0);
    v.mass_diag[0] = HF_R(1.92e8);
    v.mass_diag[1] = HF_R(3.10e8);
    v.mass_diag[2] = HF_R(1.45e12);
    v.max_speed[0] = HF_R(0.5);
    v.max_speed[1] = HF_R(0.3);
    v.max_speed[2] = (hf_real_t)(0.3 * DEG);
    v.max_accel[0] = HF_R(0.01);
    v.max_accel[1] = HF_R(0.005);
    v.max_accel[2] = (hf_real_t)(0.01 * DEG);
    v.gains.kp[0] = HF_R(5.1e4);
    v.gains.kp[1] = HF_R(7.6e4);
    v.gains.kp[2] = HF_R(3.5e8);
    return v;
}

static hf_vessel_t rov(void)
{
    hf_vessel_t v;
    memset(&v, 0, sizeof v);
    v.length_m = HF_R(1.5);
    v.mass_diag[0] = HF_R(120.0);
    v.mass_diag[1] = HF_R(180.0);
    v.mass_diag[2] = HF_R(25.0);
    v.max_speed[0] = HF_R(1.0);
    v.max_speed[1] = HF_R(0.5);
    v.max_speed[2] = (hf_real_t)(30.0 * DEG);
    v.max_accel[0] = HF_R(0.2);
    v.max_accel[1] = HF_R(0.1);
    v.max_accel[2] = (hf_real_t)(20.0 * DEG);
    v.gains.kp[0] = HF_R(800.0);
    v.gains.kp[1] = HF_R(800.0);
    v.gains.kp[2] = HF_R(300.0);
    v.depth.enabled = true;
    v.depth.kp_N_m = HF_R(400.0);
    v.depth.mass_kg = HF_R(200.0);
    v.depth.max_speed_m_s = HF_R(0.3);
    return v;
}

static void body(const hf_real_t vec[3], double psi, double *bu, double *bv)
{
    *bu = cos(psi) * (double)vec[0] + sin(psi) * (double)vec[1];
    *bv = -sin(psi) * (double)vec[0] + cos(psi) * (double)vec[1];
}

static void test_guidance__dp_jump_is_rate_limited_without_thrust_spike(void **state)
{
    (void)state;
    const hf_vessel_t v = tanker();
    hf_guid_config_t c;
    assert_int_equal(hf_guid_config_default(&c, &v, HF_R(0.1)), HF_OK);
    hf_guid_t g;
    assert_int_equal(hf_guid_init(&g, &c), HF_OK);
    const hf_real_t eta0[3] = {HF_R(0.0), HF_R(0.0), HF_R(0.0)};
    hf_guid_reset(&g, eta0, HF_R(0.0));
    /* A 20 m jump ahead and 10 m to starboard, and 10 degrees of heading. */
    const hf_real_t sp[3] = {HF_R(20.0), HF_R(10.0), (hf_real_t)(10.0 * DEG)};
    assert_int_equal(hf_guid_set_point(&g, sp), HF_OK);
    const hf_guid_input_t in = {{HF_R(0.0), HF_R(0.0), HF_R(0.0)}, HF_R(0.0)};
    hf_guid_output_t out, prev;
    memset(&prev, 0, sizeof prev);
    double max_dtau = 0.0, max_over = 0.0, max_jerk_ratio = 0.0;
    for (int k = 0; k < 30000; ++k) {
        hf_guid_step(&g, &in, &out);
        double bu, bv, au, av;
        body(out.eta_d_dot, (double)out.eta_d[2], &bu, &bv);
        body(out.eta_d_ddot, (double)out.eta_d[2], &au, &av);
        assert_true(fabs(bu) <= 0.5 + EPS && fabs(bv) <= 0.3 + EPS);
        assert_true(fabs((double)out.eta_d_dot[2]) <= 0.3 * DEG + EPS);
        assert_true(fabs(au) <= 0.01 + EPS && fabs(av) <= 0.005 + EPS);
        assert_true(fabs((double)out.eta_d_ddot[2]) <= 0.01 * DEG + EPS);
        /* The PD demand ([DP-tanker] Table 2 gains) on a vessel at rest changes by little per tick.
         */
        for (int j = 0; j < 3; ++j) {
            const double dtau =
                (double)v.gains.kp[j] * fabs((double)out.eta_d[j] - (double)prev.eta_d[j]);
            max_dtau = fmax(max_dtau, dtau / (double)v.gains.kp[j] / fabs((double)sp[j]));
            max_over = fmax(max_over, ((double)out.eta_d[j] - (double)sp[j]) / (double)sp[j]);
            /* The acceleration (feed-forward M a_d) ramps at the jerk limit, never steps. */
            const double da = fabs((double)out.eta_d_ddot[j] - (double)prev.eta_d_ddot[j]);
            max_jerk_ratio = fmax(max_jerk_ratio, da / ((double)c.jerk_max[j] * 0.1));
        }
        prev = out;
    }
    printf("DP jump: largest per-tick step %.2e of the jump, overshoot %.2e of the jump, "
           "largest acceleration change %.3f of jerk_max dt\n",
           max_dtau, max_over, max_jerk_ratio);
    assert_true(max_jerk_ratio <= 1.0 + 1e-3);
    assert_true(max_jerk_ratio > 0.5); /* the limit was reached: it is what shaped the start */
    /* A raw jump would be a step of the whole jump in one tick. */
    assert_true(max_dtau < 1e-3);
    assert_true(max_over < 1e-3);
    for (int j = 0; j < 3; ++j) {
        assert_true(fabs((double)out.eta_d[j] - (double)sp[j]) < 1e-3 * fabs((double)sp[j]));
        assert_true(fabs((double)out.eta_d_dot[j]) < 1e-4);
    }
}

static void test_guidance__dp_heading_takes_the_short_way_across_pi(void **state)
{
    (void)state;
    const hf_vessel_t v = rov();
    hf_guid_config_t c;
    assert_int_equal(hf_guid_config_default(&c, &v, HF_R(0.05)), HF_OK);
    hf_guid_t g;
    assert_int_equal(hf_guid_init(&g, &c), HF_OK);
    const hf_real_t eta0[3] = {HF_R(0.0), HF_R(0.0), (hf_real_t)(170.0 * DEG)};
    hf_guid_reset(&g, eta0, HF_R(0.0));
    const hf_real_t sp[3] = {HF_R(0.0), HF_R(0.0), (hf_real_t)(-170.0 * DEG)};
    assert_int_equal(hf_guid_set_point(&g, sp), HF_OK);
    const hf_guid_input_t in = {{HF_R(0.0), HF_R(0.0), HF_R(0.0)}, HF_R(0.0)};
    hf_guid_output_t out;
    for (int k = 0; k < 2000; ++k) {
        hf_guid_step(&g, &in, &out);
        /* Through 180 deg, never through 0: |psi| stays above 169 deg. */
        assert_true(fabs((double)out.eta_d[2]) > 169.0 * DEG);
        assert_true((double)out.eta_d_dot[2] >= -EPS);
    }
    assert_true(fabs((double)out.eta_d[2] + 170.0 * DEG) < 1e-3);
}

/* The [ROV-Walsh] track (m, m, deg), 2 m deep, with depth changes on two legs. */
static const double paper_wp[6][4] = {{10, 10, 0, 2},   {10, 90, 90, 2}, {30, 90, 0, 5},
                                      {30, 10, 270, 5}, {60, 10, 0, 3},  {60, 90, 90, 3}};

static void load_paper_track(hf_waypoint_t wp[6])
{
    for (int i = 0; i < 6; ++i) {
        wp[i].x_m = (hf_real_t)paper_wp[i][0];
        wp[i].y_m = (hf_real_t)paper_wp[i][1];
        wp[i].psi_rad = (hf_real_t)(paper_wp[i][2] * DEG);
        wp[i].z_m = (hf_real_t)paper_wp[i][3];
        wp[i].speed_m_s = HF_R(0.0);
    }
}

static void test_guidance__rov_paper_track_passes_waypoints_within_limits(void **state)
{
    (void)state;
    const hf_vessel_t v = rov();
    hf_guid_config_t c;
    assert_int_equal(hf_guid_config_default(&c, &v, HF_R(0.05)), HF_OK);
    static hf_guid_t g;
    assert_int_equal(hf_guid_init(&g, &c), HF_OK);
    const hf_real_t eta0[3] = {HF_R(10.0), HF_R(10.0), HF_R(0.0)};
    hf_guid_reset(&g, eta0, HF_R(0.0));
    hf_waypoint_t wp[6];
    load_paper_track(wp);
    assert_int_equal(hf_guid_set_track(&g, wp, 6), HF_OK);
    /* A perfect follower: the vessel is where the reference is. */
    hf_guid_input_t in = {{eta0[0], eta0[1], eta0[2]}, HF_R(0.0)};
    hf_guid_output_t out;
    double min_dist[6] = {1e9, 1e9, 1e9, 1e9, 1e9, 1e9};
    double max_bu = 0.0, max_bv = 0.0;
    int legs_seen = 0;
    uint32_t last_leg = 0;
    double t_done = -1.0;
    double leg_psi = 0.0;
    int leg_psi_leg = -1;
    for (int k = 0; k < 20 * 60 * 10; ++k) {
        hf_guid_step(&g, &in, &out);
        if (out.phase == HF_GUID_TRANSIT) {
            /* Heading constant on a leg (bit for bit): the leg's waypoint heading, as the
             * turn's reference model left it (within its 1e-3 rad settling bound). */
            const double psi_leg = paper_wp[out.leg][2] * DEG;
            if (leg_psi_leg != (int)out.leg) {
                leg_psi = (double)out.eta_d[2];
                leg_psi_leg = (int)out.leg;
            }
            assert_true((double)out.eta_d[2] == leg_psi);
            assert_true(fabs(atan2(sin(leg_psi - psi_leg), cos(leg_psi - psi_leg))) < 1e-3);
            assert_true((double)out.eta_d_dot[2] == 0.0);
        }
        double bu, bv;
        body(out.eta_d_dot, (double)out.eta_d[2], &bu, &bv);
        max_bu = fmax(max_bu, fabs(bu));
        max_bv = fmax(max_bv, fabs(bv));
        assert_true(fabs(bu) <= 1.0 + EPS && fabs(bv) <= 0.5 + EPS);
        assert_true(fabs((double)out.z_d_dot) <= 0.3 + EPS);
        for (int i = 0; i < 6; ++i) {
            min_dist[i] = fmin(min_dist[i], hypot((double)out.eta_d[0] - paper_wp[i][0],
                                                  (double)out.eta_d[1] - paper_wp[i][1]));
        }
        if (out.leg != last_leg) {
            ++legs_seen;
            /* Leaving waypoint last_leg: it was reached, at its heading and depth. */
            const double dpsi = (double)out.eta_d[2] - paper_wp[last_leg][2] * DEG;
            assert_true(fabs(atan2(sin(dpsi), cos(dpsi))) < 2e-3);
            last_leg = out.leg;
        }
        if (out.track_done && t_done < 0.0) {
            t_done = k * 0.05;
        }
        for (int j = 0; j < 3; ++j) {
            in.eta[j] = out.eta_d[j];
        }
        in.z_m = out.z_d;
    }
    printf("track: done at %.1f s, %d leg changes, max body speed surge %.3f sway %.3f m/s\n",
           t_done, legs_seen, max_bu, max_bv);
    assert_true(out.track_done);
    assert_int_equal(legs_seen, 5);
    for (int i = 0; i < 6; ++i) {
        assert_true(min_dist[i] < 1e-3);
    }
    /* Every leg of the paper's track is flown forward at the surge limit, no sway at all. */
    assert_true(max_bv < 2e-3); /* the heading is within 1e-3 rad of the leg's */
    assert_true(max_bu > 0.99);
    assert_true(fabs((double)out.eta_d[0] - 60.0) < 1e-3 &&
                fabs((double)out.eta_d[1] - 90.0) < 1e-3);
    assert_true(fabs((double)out.z_d - 3.0) < 1e-3);
    /* Time: legs of 80, 20, 80, 30, 80 m at 1 m/s at most, plus the turns. */
    assert_true(t_done > 290.0);
}

static void test_guidance__crabwise_leg_runs_at_the_sway_limit(void **state)
{
    (void)state;
    const hf_vessel_t v = rov();
    hf_guid_config_t c;
    assert_int_equal(hf_guid_config_default(&c, &v, HF_R(0.05)), HF_OK);
    hf_guid_t g;
    assert_int_equal(hf_guid_init(&g, &c), HF_OK);
    const hf_real_t eta0[3] = {HF_R(0.0), HF_R(0.0), HF_R(0.0)};
    hf_guid_reset(&g, eta0, HF_R(0.0));
    /* 20 m to starboard at heading 0, then 20 m diagonally at heading 0. */
    const hf_waypoint_t wp[2] = {{HF_R(0.0), HF_R(20.0), HF_R(0.0), HF_R(0.0), HF_R(0.0)},
                                 {HF_R(20.0), HF_R(40.0), HF_R(0.0), HF_R(0.0), HF_R(0.0)}};
    assert_int_equal(hf_guid_set_track(&g, wp, 2), HF_OK);
    hf_guid_input_t in = {{HF_R(0.0), HF_R(0.0), HF_R(0.0)}, HF_R(0.0)};
    hf_guid_output_t out;
    double max_v[2][2] = {{0, 0}, {0, 0}};
    for (int k = 0; k < 4000; ++k) {
        hf_guid_step(&g, &in, &out);
        double bu, bv;
        body(out.eta_d_dot, (double)out.eta_d[2], &bu, &bv);
        max_v[out.leg][0] = fmax(max_v[out.leg][0], fabs(bu));
        max_v[out.leg][1] = fmax(max_v[out.leg][1], fabs(bv));
        for (int j = 0; j < 3; ++j) {
            in.eta[j] = out.eta_d[j];
        }
    }
    assert_true(out.track_done);
    /* Leg 0: pure sway at the sway limit. Leg 1 at 45 deg: the sway limit binds, so the
     * speed along the leg is 0.5 / sin 45 and the surge component equals the sway one. */
    assert_true(max_v[0][0] < 1e-6 && fabs(max_v[0][1] - 0.5) < 1e-6);
    assert_true(fabs(max_v[1][1] - 0.5) < 1e-6 && fabs(max_v[1][0] - 0.5) < 1e-6);
}

static void test_guidance__track_waits_for_a_lagging_vessel(void **state)
{
    (void)state;
    const hf_vessel_t v = rov();
    hf_guid_config_t c;
    assert_int_equal(hf_guid_config_default(&c, &v, HF_R(0.05)), HF_OK);
    hf_guid_t g;
    assert_int_equal(hf_guid_init(&g, &c), HF_OK);
    const hf_real_t eta0[3] = {HF_R(0.0), HF_R(0.0), HF_R(0.0)};
    hf_guid_reset(&g, eta0, HF_R(0.0));
    const hf_waypoint_t wp[2] = {{HF_R(5.0), HF_R(0.0), HF_R(0.0), HF_R(0.0), HF_R(0.0)},
                                 {HF_R(10.0), HF_R(0.0), HF_R(0.0), HF_R(0.0), HF_R(0.0)}};
    assert_int_equal(hf_guid_set_track(&g, wp, 2), HF_OK);
    /* The vessel is stuck at the start: the reference flies leg 0 to waypoint 0 and waits
     * there for the vessel before leg 1. */
    const hf_guid_input_t stuck = {{HF_R(0.0), HF_R(0.0), HF_R(0.0)}, HF_R(0.0)};
    hf_guid_output_t out;
    for (int k = 0; k < 4000; ++k) {
        hf_guid_step(&g, &stuck, &out);
    }
    assert_int_equal(out.leg, 1);
    assert_int_equal(out.phase, HF_GUID_TURN);
    assert_true(fabs((double)out.eta_d[0] - 5.0) < 1e-6);
    /* Once the vessel arrives, the track goes on. */
    const hf_guid_input_t there = {{HF_R(5.1), HF_R(0.0), HF_R(0.0)}, HF_R(0.0)};
    hf_guid_step(&g, &there, &out);
    assert_int_equal(out.leg, 1);
    assert_int_equal(out.phase, HF_GUID_TRANSIT);
}

static void test_guidance__rejects_bad_input(void **state)
{
    (void)state;
    const hf_vessel_t v = rov();
    hf_guid_config_t c;
    assert_int_equal(hf_guid_config_default(NULL, &v, HF_R(0.05)), HF_E_ARG);
    assert_int_equal(hf_guid_config_default(&c, &v, HF_R(0.05)), HF_OK);
    hf_guid_t g;
    hf_guid_config_t bad = c;
    bad.v_max[1] = HF_R(0.0);
    assert_int_equal(hf_guid_init(&g, &bad), HF_E_RANGE);
    bad = c;
    bad.omega[0] = (hf_real_t)NAN;
    assert_int_equal(hf_guid_init(&g, &bad), HF_E_ARG);
    bad = c;
    bad.jerk_max[2] = HF_R(-1.0);
    assert_int_equal(hf_guid_init(&g, &bad), HF_E_RANGE);
    bad.jerk_max[2] = (hf_real_t)INFINITY;
    assert_int_equal(hf_guid_init(&g, &bad), HF_E_ARG);
    bad.jerk_max[2] = HF_R(0.0); /* 0: no jerk limit, accepted */
    assert_int_equal(hf_guid_init(&g, &bad), HF_OK);
    assert_int_equal(hf_guid_init(&g, &c), HF_OK);
    const hf_real_t sp[3] = {HF_R(1.0), HF_R(2.0), HF_R(0.5)};
    assert_int_equal(hf_guid_set_point(&g, sp), HF_OK);
    const hf_real_t nan_sp[3] = {HF_R(1.0), (hf_real_t)NAN, HF_R(0.5)};
    assert_int_equal(hf_guid_set_point(&g, nan_sp), HF_E_ARG);
    assert_int_equal(hf_guid_set_depth(&g, (hf_real_t)INFINITY), HF_E_ARG);
    assert_int_equal(g.n_bad_input, 2);
    /* The old set point is kept. */
    hf_guid_input_t in = {{(hf_real_t)NAN, HF_R(0.0), HF_R(0.0)}, (hf_real_t)NAN};
    hf_guid_output_t out;
    for (int k = 0; k < 3000; ++k) {
        hf_guid_step(&g, &in, &out);
        for (int j = 0; j < 3; ++j) {
            assert_true(hf_isfinite(out.eta_d[j]) && hf_isfinite(out.eta_d_dot[j]));
        }
    }
    assert_true(fabs((double)out.eta_d[1] - 2.0) < 1e-3);
    static hf_waypoint_t many[HF_GUID_MAX_WP + 1];
    assert_int_equal(hf_guid_set_track(&g, many, HF_GUID_MAX_WP + 1), HF_E_CAPACITY);
    assert_int_equal(hf_guid_set_track(&g, many, 0), HF_E_ARG);
    many[3].z_m = (hf_real_t)NAN;
    assert_int_equal(hf_guid_set_track(&g, many, 5), HF_E_ARG);
}

static void test_guidance__waypoint_speed_limits_the_leg(void **state)
{
    (void)state;
    const hf_vessel_t v = rov();
    hf_guid_config_t c;
    assert_int_equal(hf_guid_config_default(&c, &v, HF_R(0.05)), HF_OK);
    hf_guid_t g;
    assert_int_equal(hf_guid_init(&g, &c), HF_OK);
    const hf_real_t eta0[3] = {HF_R(0.0), HF_R(0.0), HF_R(0.0)};
    hf_guid_reset(&g, eta0, HF_R(0.0));
    /* 20 m ahead at 0.3 m/s, 20 m more at the vessel's limit (0), 20 m at 5 m/s (clamped). */
    const hf_waypoint_t wp[3] = {{HF_R(20.0), HF_R(0.0), HF_R(0.0), HF_R(0.0), HF_R(0.3)},
                                 {HF_R(40.0), HF_R(0.0), HF_R(0.0), HF_R(0.0), HF_R(0.0)},
                                 {HF_R(60.0), HF_R(0.0), HF_R(0.0), HF_R(0.0), HF_R(5.0)}};
    assert_int_equal(hf_guid_set_track(&g, wp, 3), HF_OK);
    hf_guid_input_t in = {{HF_R(0.0), HF_R(0.0), HF_R(0.0)}, HF_R(0.0)};
    hf_guid_output_t out;
    memset(&out, 0, sizeof out);
    double max_u[3] = {0, 0, 0};
    for (int k = 0; k < 8000 && !out.track_done; ++k) {
        hf_guid_step(&g, &in, &out);
        if (out.leg < 3U) {
            max_u[out.leg] = fmax(max_u[out.leg], fabs((double)out.eta_d_dot[0]));
        }
        for (int j = 0; j < 3; ++j) {
            in.eta[j] = out.eta_d[j];
        }
    }
    assert_true(out.track_done);
    assert_true(fabs(max_u[0] - 0.3) < 1e-6);
    assert_true(fabs(max_u[1] - (double)v.max_speed[0]) < 1e-6);
    assert_true(fabs(max_u[2] - (double)v.max_speed[0]) < 1e-6);
    /* A negative or non-finite speed is refused. */
    hf_waypoint_t bad = wp[0];
    bad.speed_m_s = HF_R(-0.1);
    assert_int_equal(hf_guid_set_track(&g, &bad, 1), HF_E_ARG);
    bad.speed_m_s = (hf_real_t)NAN;
    assert_int_equal(hf_guid_set_track(&g, &bad, 1), HF_E_ARG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_guidance__waypoint_speed_limits_the_leg),
        cmocka_unit_test(test_guidance__dp_jump_is_rate_limited_without_thrust_spike),
        cmocka_unit_test(test_guidance__dp_heading_takes_the_short_way_across_pi),
        cmocka_unit_test(test_guidance__rov_paper_track_passes_waypoints_within_limits),
        cmocka_unit_test(test_guidance__crabwise_leg_runs_at_the_sway_limit),
        cmocka_unit_test(test_guidance__track_waits_for_a_lagging_vessel),
        cmocka_unit_test(test_guidance__rejects_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
