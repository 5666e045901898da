/// @file test_controller.c
/// The controller tick in closed loop with small plants written here (LF 3-DOF hull, ideal
/// thrusters whose forces are recomputed from the commands, not taken from the status):
/// the tanker of [DP-tanker] holding its BLS against a constant environment, the ROV of [ROV-Walsh]
/// on its track with depth changes, with and without a failed thruster; a failure excluded in
/// the same tick; saturation holding the integral; bit-for-bit determinism; garbage inputs.
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hf_controller.h"
#include "hf_math.h"
#include "hf_test_vessels.h"

#define PI_D 3.14159265358979323846
#define DEG  (PI_D / 180.0)

/* ---- PRNG ------------------------------------------------------------------------------- */
static uint64_t rng_s = 1;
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

/* ---- plant: LF hull (+ heave), thrust recomputed from the commands ------------------------ */
typedef struct {
    double eta[3], nu[3], z, w;
    double f_env[3];  /* earth-frame constant force (N, N, N m) */
    double cur[2];    /* earth-frame current velocity, m/s */
    double heave_env; /* N, down positive (net buoyancy) */
} plant_t;

/* Body-frame force of the commands: each thruster pushes along direction + angle. */
static void cmd_force(const hf_vessel_t *v, const hf_thrmap_output_t *c, double tau[3],
                      double *heave)
{
    tau[0] = tau[1] = tau[2] = 0.0;
    *heave = 0.0;
    for (uint32_t i = 0; i < v->n_thrusters; ++i) {
        const hf_thruster_cfg_t *t = &v->thr[i];
        const double f = (double)c->cmd[i].thrust_N;
        if (t->type == HF_THR_VERTICAL) {
            *heave += f;
            continue;
        }
        const double a = (double)t->direction_rad + (double)c->cmd[i].angle_rad;
        const double fx = f * cos(a), fy = f * sin(a);
        tau[0] += fx;
        tau[1] += fy;
        tau[2] += (double)t->x_m * fy - (double)t->y_m * fx;
    }
}

/* The test plants' own linear hull damping (N s/m, N s/m, N m s/rad), not the vessel file's
 * damp_lin (the controller's model, derived from the full plant's quadratic loads at an
 * operating point: tools/derive_damping.py): the tanker's older estimate, the ROV's linear
 * part. So the controller runs against a hull it does not model exactly. */
static void hull_damping(const hf_vessel_t *v, double d[3])
{
    const bool tanker = (double)v->length_m > 100.0;
    d[0] = tanker ? 1.0e6 : 60.0;
    d[1] = tanker ? 4.0e6 : 150.0;
    d[2] = tanker ? 1.0e10 : 20.0;
}

static void plant_step(plant_t *p, const hf_vessel_t *v, const double tau[3], double heave,
                       double dt)
{
    double damp[3];
    hull_damping(v, damp);
    const int nsub = 10;
    const double h = dt / nsub;
    for (int k = 0; k < nsub; ++k) {
        const double c = cos(p->eta[2]), s = sin(p->eta[2]);
        const double fb[3] = {c * p->f_env[0] + s * p->f_env[1], -s * p->f_env[0] + c * p->f_env[1],
                              p->f_env[2]};
        const double ucb = c * p->cur[0] + s * p->cur[1], vcb = -s * p->cur[0] + c * p->cur[1];
        const double nur[3] = {p->nu[0] - ucb, p->nu[1] - vcb, p->nu[2]};
        for (int j = 0; j < 3; ++j) {
            p->nu[j] += h * (tau[j] + fb[j] - damp[j] * nur[j]) / (double)v->mass_diag[j];
        }
        p->eta[0] += h * (c * p->nu[0] - s * p->nu[1]);
        p->eta[1] += h * (s * p->nu[0] + c * p->nu[1]);
        p->eta[2] += h * p->nu[2];
        p->w += h * (heave + p->heave_env - (double)v->depth.damp_N_s_m * p->w) /
                (double)v->depth.mass_kg;
        p->z += h * p->w;
    }
}

/* Every command finite and within its thruster's rating. */
static void assert_commands_sane(const hf_vessel_t *v, const hf_controller_output_t *o)
{
    for (uint32_t i = 0; i < v->n_thrusters; ++i) {
        const hf_thr_cmd_t *c = &o->thr.cmd[i];
        assert_true(hf_isfinite(c->thrust_N) && hf_isfinite(c->angle_rad) &&
                    hf_isfinite(c->speed_rps));
        assert_true((double)c->thrust_N <= (double)v->thr[i].max_fwd_N * (1.0 + 1e-5));
        assert_true((double)c->thrust_N >= -(double)v->thr[i].max_rev_N * (1.0 + 1e-5) - 1e-6);
    }
    for (int j = 0; j < 3; ++j) {
        assert_true(hf_isfinite(o->st.tau_demand[j]) && hf_isfinite(o->st.tau_achieved[j]));
    }
}

typedef struct {
    const hf_vessel_t *v;
    hf_controller_t *ctl;
    plant_t p;
    double dt;
    double meas_std[3];
    double wave_amp[3]; /* 1st-order wave motion amplitude per axis (m, m, rad) */
    double wave_w;
    double t;
    hf_mask_t ready;
} loop_t;

static hf_controller_output_t loop_tick(loop_t *L)
{
    hf_controller_input_t in;
    memset(&in, 0, sizeof in);
    in.timestamp_us = (int64_t)(L->t * 1e6);
    for (int j = 0; j < 3; ++j) {
        in.z[j] = (hf_real_t)(L->p.eta[j] + L->wave_amp[j] * sin(L->wave_w * L->t + j) +
                              L->meas_std[j] * nrand());
    }
    in.z_valid = true;
    in.depth_m = (hf_real_t)(L->p.z + 0.02 * nrand());
    in.depth_valid = true;
    in.ready = L->ready;
    hf_controller_output_t o;
    hf_controller_step(L->ctl, &in, &o);
    assert_commands_sane(L->v, &o);
    double tau[3], heave;
    cmd_force(L->v, &o.thr, tau, &heave);
    plant_step(&L->p, L->v, tau, heave, L->dt);
    L->t += L->dt;
    return o;
}

static double bls_error(const loop_t *L, const double sp[2])
{
    const double c = cos(L->p.eta[2]), s = sin(L->p.eta[2]);
    const double bx = L->p.eta[0] + c * 120.0, by = L->p.eta[1] + s * 120.0;
    return hypot(bx - sp[0], by - sp[1]);
}

/* The tanker on station for two hours against a constant push. */
static hf_controller_output_t run_tanker_dp(hf_controller_t *ctl, const hf_vessel_t *v,
                                            const double f_env[3], double *mean_e, double *max_e,
                                            double t_from)
{
    rng_s = 2024;
    loop_t L = {v,
                ctl,
                {{0, 0, 0}, {0, 0, 0}, 0, 0, {f_env[0], f_env[1], f_env[2]}, {0, 0}, 0},
                0.1,
                {0.3, 0.3, 0.2 * DEG},
                {0.5, 0.3, 0.2 * DEG},
                2.0 * PI_D / 8.64,
                0.0,
                0x3F};
    const hf_real_t sp[3] = {HF_R(120.0), HF_R(0.0), HF_R(0.0)};
    assert_int_equal(hf_controller_set_point(ctl, sp), HF_OK);
    const double spd[2] = {120.0, 0.0};
    *max_e = 0.0;
    *mean_e = 0.0;
    long n = 0;
    hf_controller_output_t o;
    for (long k = 0; k < 72000; ++k) {
        o = loop_tick(&L);
        if (L.t > t_from) {
            const double e = bls_error(&L, spd);
            *max_e = fmax(*max_e, e);
            *mean_e += e;
            ++n;
        }
    }
    *mean_e /= (double)n;
    return o;
}

static void test_controller__tanker_windowed_integral_removes_offset_at_its_rate(void **state)
{
    (void)state;
    /* The shipped gains (Table 2 of [DP-tanker], yaw stiffer), no disturbance feed-forward: a
     * 400 kN push from ahead. PD alone
     * would leave F / kp = 7.84 m; the windowed integral removes it with the time constant kp T_I /
     * K_I = 1e4 s (quasi-static: F_I' = (K_I/T_I) (F - F_I) / kp), so the mean offset over the
     * second hour is 7.84 (1e4/3600)(e^-0.36 - e^-0.72) = 4.59 m. */
    static hf_controller_t ctl;
    const hf_vessel_t v = hf_test_tanker();
    hf_controller_config_t cfg;
    assert_int_equal(hf_controller_config_default(&cfg, &v, HF_R(0.1)), HF_OK);
    assert_int_equal(hf_controller_init(&ctl, &v, &cfg), HF_OK);
    assert_false((ctl.alloc.method == HF_ALLOC_WALSH));
    const double f_env[3] = {-4.0e5, 0.0, 0.0};
    double mean_e, max_e;
    const hf_controller_output_t o = run_tanker_dp(&ctl, &v, f_env, &mean_e, &max_e, 3600.0);
    const double tc = 5.1e4 * 100.0 / 5.1e2, e_pd = 4.0e5 / 5.1e4;
    const double expect = e_pd * tc / 3600.0 * (exp(-3600.0 / tc) - exp(-7200.0 / tc));
    const double fi_expect = 4.0e5 * (1.0 - exp(-7200.0 / tc));
    printf("tanker DP, shipped gains: BLS offset over the second hour mean %.2f m (first-order "
           "prediction %.2f m), max %.2f m; F_I surge %.4g N (prediction %.4g N); bias "
           "estimate %.4g N\n",
           mean_e, expect, max_e, (double)o.st.f_i[0], fi_expect, (double)o.st.est.bias[0]);
    assert_true(o.st.ready);
    assert_true(fabs(mean_e - expect) < 0.1 * expect);
    assert_true(fabs((double)o.st.f_i[0] - fi_expect) < 0.1 * fi_expect);
    /* The estimator saw the push all along. */
    assert_true(fabs((double)o.st.est.bias[0] + 4.0e5) < 0.05 * 4.0e5);
    assert_int_equal(o.st.count.ticks, 72000);
}

static void test_controller__tanker_with_bias_feedforward_holds_bls(void **state)
{
    (void)state;
    /* The same vessel with the EKF's bias fed forward, a push with sway and yaw parts. */
    static hf_controller_t ctl;
    hf_vessel_t v = hf_test_tanker();
    hf_controller_config_t cfg;
    assert_int_equal(hf_controller_config_default(&cfg, &v, HF_R(0.1)), HF_OK);
    assert_false(cfg.bias_feedforward); /* the paper's default: integral only */
    v.bias_feedforward = true;          /* [control] bias_feedforward = true */
    assert_int_equal(hf_controller_config_default(&cfg, &v, HF_R(0.1)), HF_OK);
    assert_true(cfg.bias_feedforward);
    assert_int_equal(hf_controller_init(&ctl, &v, &cfg), HF_OK);
    const double f_env[3] = {-4.0e5, 1.0e5, -2.0e7};
    double mean_e, max_e;
    (void)run_tanker_dp(&ctl, &v, f_env, &mean_e, &max_e, 1800.0);
    printf("tanker DP, bias feed-forward: BLS distance after 30 min mean %.2f m, max %.2f m\n",
           mean_e, max_e);
    assert_true(mean_e < 0.5);
    assert_true(max_e < 1.5);
}

/* The waypoints of the [ROV-Walsh] track (x m, y m, heading deg, depth m). */
static const double paper_wp[6][4] = {{10, 10, 0, 2},   {10, 90, 90, 2}, {30, 90, 0, 4},
                                      {30, 10, 270, 4}, {60, 10, 0, 3},  {60, 90, 90, 3}};

/* Distance of point (x, y) from the polyline of the paper track. */
static double track_dist(double x, double y)
{
    double best = 1e9;
    for (int i = 0; i + 1 < 6; ++i) {
        const double ax = paper_wp[i][0], ay = paper_wp[i][1];
        const double bx = paper_wp[i + 1][0], by = paper_wp[i + 1][1];
        const double dx = bx - ax, dy = by - ay;
        double u = ((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy);
        u = u < 0 ? 0 : (u > 1 ? 1 : u);
        best = fmin(best, hypot(x - ax - u * dx, y - ay - u * dy));
    }
    return best;
}

static void run_rov_track(hf_mask_t ready, const char *label)
{
    static hf_controller_t ctl;
    hf_vessel_t v = hf_test_rov();
    /* This test plant is linear (the full plant's damping is quadratic, which the vessel file's
     * damp_lin linearises at the 0.3 m/s track's operating point): the controller is told the
     * test hull's damping, so the test checks guidance, allocation and depth, not the model. */
    double d_hull[3];
    hull_damping(&v, d_hull);
    for (int j = 0; j < 3; ++j) {
        v.damp_lin[j] = (hf_real_t)d_hull[j];
    }
    hf_controller_config_t cfg;
    assert_int_equal(hf_controller_config_default(&cfg, &v, HF_R(0.05)), HF_OK);
    /* Estimator told the simulated sensors' noise (the WF model is the default for a
     * submerged vehicle). */
    for (int j = 0; j < 3; ++j) {
        cfg.ekf.meas_std[j] = (hf_real_t)(j < 2 ? 0.05 : 0.2 * DEG);
    }
    assert_int_equal(hf_controller_init(&ctl, &v, &cfg), HF_OK);
    assert_true((ctl.alloc.method == HF_ALLOC_WALSH));
    rng_s = 77;
    /* 0.3 m/s current from 135 deg (flowing towards 315 deg), slightly buoyant (-20 N). */
    const double cur[2] = {-0.3 * cos(135.0 * DEG), -0.3 * sin(135.0 * DEG)};
    loop_t L = {&v,
                &ctl,
                {{10, 10, 0}, {0, 0, 0}, 2.0, 0, {0, 0, 0}, {cur[0], cur[1]}, -20.0},
                0.05,
                {0.05, 0.05, 0.2 * DEG},
                {0.02, 0.02, 0.1 * DEG},
                2.0 * PI_D / 6.0,
                0.0,
                ready};
    hf_waypoint_t wp[6];
    for (int i = 0; i < 6; ++i) {
        wp[i].x_m = (hf_real_t)paper_wp[i][0];
        wp[i].y_m = (hf_real_t)paper_wp[i][1];
        wp[i].psi_rad = (hf_real_t)(paper_wp[i][2] * DEG);
        wp[i].z_m = (hf_real_t)paper_wp[i][3];
        wp[i].speed_m_s = HF_R(0.0); /* the vessel's limits */
    }
    assert_int_equal(hf_controller_set_track(&ctl, wp, 6), HF_OK);
    hf_controller_output_t o;
    double max_dev = 0.0, max_ref_err = 0.0, max_zerr_hold = 0.0, rms_dev = 0.0;
    long n_dev = 0;
    double t_done = -1.0;
    for (long k = 0; k < 20 * 900; ++k) {
        o = loop_tick(&L);
        if (L.t > 5.0) {
            const double dev = track_dist(L.p.eta[0], L.p.eta[1]);
            max_dev = fmax(max_dev, dev);
            if (t_done < 0.0) {
                rms_dev += dev * dev;
                ++n_dev;
            }
            max_ref_err = fmax(max_ref_err, hypot(L.p.eta[0] - (double)o.st.ref.eta_d[0],
                                                  L.p.eta[1] - (double)o.st.ref.eta_d[1]));
        }
        if (o.st.ref.track_done && t_done < 0.0) {
            t_done = L.t;
        }
        if (t_done > 0.0 && L.t > t_done + 30.0) {
            max_zerr_hold = fmax(max_zerr_hold, fabs(L.p.z - 3.0));
        }
        /* Failed thrusters get no thrust. */
        for (uint32_t i = 0; i < 6; ++i) {
            if (((ready >> i) & 1U) == 0U) {
                assert_true(o.thr.cmd[i].thrust_N == HF_R(0.0));
            }
        }
    }
    rms_dev = sqrt(rms_dev / (double)n_dev);
    printf(
        "ROV track (%s): done at %.0f s, distance from the track rms %.3f m max %.3f m, "
        "from the reference max %.3f m; final (%.2f, %.2f, %.1f deg, z %.2f m); depth error after "
        "arrival <= %.3f m\n",
        label, t_done, rms_dev, max_dev, max_ref_err, L.p.eta[0], L.p.eta[1], L.p.eta[2] / DEG,
        L.p.z, max_zerr_hold);
    assert_true(t_done > 0.0 && t_done < 800.0);
    assert_true(max_dev < 0.75); /* half the ROV's length; the worst is in the 90 deg turns */
    assert_true(rms_dev < 0.2);
    assert_true(hypot(L.p.eta[0] - 60.0, L.p.eta[1] - 90.0) < 0.3);
    assert_true(fabs(atan2(sin(L.p.eta[2] - 90.0 * DEG), cos(L.p.eta[2] - 90.0 * DEG))) <
                2.0 * DEG);
    assert_true(max_zerr_hold < 0.1);
}

static void test_controller__rov_tracks_paper_waypoints_with_depth(void **state)
{
    (void)state;
    run_rov_track(0x3F, "all thrusters");
}

static void test_controller__rov_tracks_paper_waypoints_thruster_3_failed(void **state)
{
    (void)state;
    run_rov_track(0x3F & ~(1U << 2), "thruster 3 failed");
}

static void test_controller__failed_thrusters_excluded_in_the_same_tick(void **state)
{
    (void)state;
    static hf_controller_t ctl;
    const hf_vessel_t v = hf_test_tanker();
    hf_controller_config_t cfg;
    assert_int_equal(hf_controller_config_default(&cfg, &v, HF_R(0.1)), HF_OK);
    assert_int_equal(hf_controller_init(&ctl, &v, &cfg), HF_OK);
    rng_s = 5;
    loop_t L = {&v,
                &ctl,
                {{0, 0, 0}, {0, 0, 0}, 0, 0, {-2.0e5, 1.0e5, 1.0e7}, {0, 0}, 0},
                0.1,
                {0.3, 0.3, 0.2 * DEG},
                {0, 0, 0},
                1.0,
                0.0,
                0x3F};
    hf_controller_output_t o;
    for (int k = 0; k < 6000; ++k) {
        o = loop_tick(&L);
    }
    assert_true(fabs((double)o.thr.cmd[0].thrust_N) > 1.0);
    /* the paper's worst single failure: power group 1 = No.1 + No.3. */
    const double spd[2] = {120.0, 0.0};
    const double e_fail = bls_error(&L, spd);
    const hf_mask_t g1 = hf_vessel_group_mask(&v, 1);
    assert_int_equal(g1, 0x5);
    L.ready = 0x3F & ~g1;
    o = loop_tick(&L);
    assert_true(o.thr.cmd[0].thrust_N == HF_R(0.0) && o.thr.cmd[2].thrust_N == HF_R(0.0));
    /* Columns: No.1 tunnel 0, No.2 tunnel 1, No.3 azimuth (fx, fy) 2 and 3. */
    assert_true(o.f[0] == HF_R(0.0) && o.f[2] == HF_R(0.0) && o.f[3] == HF_R(0.0));
    assert_true(o.f[1] != HF_R(0.0));
    /* The status reports what the (rate-limited) commands give. */
    double tau[3], heave;
    cmd_force(&v, &o.thr, tau, &heave);
    for (int j = 0; j < 3; ++j) {
        const double scale = j < 2 ? 1e5 : 1e7;
        assert_true(fabs(tau[j] - (double)o.st.tau_achieved[j]) < 1e-6 * scale);
    }
    assert_int_equal(o.st.count.ready_changes, 1);
    /* The others move at most at their rates and give the demand within a few seconds (it is
     * well within their capacity). */
    hf_thrmap_output_t prev = o.thr;
    int met_at = -1;
    for (int k = 0; k < 3000; ++k) {
        o = loop_tick(&L);
        assert_true(o.thr.cmd[0].thrust_N == HF_R(0.0) && o.thr.cmd[2].thrust_N == HF_R(0.0));
        for (uint32_t i = 0; i < v.n_thrusters; ++i) {
            const double dn = fabs((double)(o.thr.cmd[i].speed_rps - prev.cmd[i].speed_rps));
            assert_true(dn <= (double)v.thr[i].speed_rate_rps_s * 0.1 * (1.0 + 1e-6));
        }
        prev = o.thr;
        cmd_force(&v, &o.thr, tau, &heave);
        bool met = true;
        for (int j = 0; j < 3; ++j) {
            const double scale = j < 2 ? 1e5 : 1e7;
            met = met && fabs(tau[j] - (double)o.st.tau_demand[j]) < 1e-3 * scale;
        }
        if (met && met_at < 0) {
            met_at = k + 1;
        }
    }
    assert_true(met_at >= 0 && met_at < 200);
    printf("worst single failure: demand met again %d ticks after the loss\n", met_at);
    /* On station as before (the paper: the worst single failure changes little). */
    printf("worst single failure: BLS distance at the failure %.2f m, 300 s later %.2f m\n", e_fail,
           bls_error(&L, spd));
    assert_true(fabs(bls_error(&L, spd) - e_fail) < 0.5);
}

static void test_controller__saturation_holds_the_integral(void **state)
{
    (void)state;
    /* 50 min against a feasible 1 MN push from astern builds up F_I; then the push grows to
     * 3 MN, more than the thrusters can give astern (about 1.6 MN): the allocator saturates in
     * surge and F_I stops growing in that axis, although the offset grows by metres. */
    static hf_controller_t ctl;
    const hf_vessel_t v = hf_test_tanker();
    hf_controller_config_t cfg;
    assert_int_equal(hf_controller_config_default(&cfg, &v, HF_R(0.1)), HF_OK);
    assert_int_equal(hf_controller_init(&ctl, &v, &cfg), HF_OK);
    rng_s = 9;
    loop_t L = {&v,
                &ctl,
                {{0, 0, 0}, {0, 0, 0}, 0, 0, {1.0e6, 0.0, 0.0}, {0, 0}, 0},
                0.1,
                {0.3, 0.3, 0.2 * DEG},
                {0, 0, 0},
                1.0,
                0.0,
                0x3F};
    hf_controller_output_t o;
    long ramp_short = 0;
    for (long k = 0; k < 30000; ++k) {
        o = loop_tick(&L);
        /* Short only while a rate limit holds the shaft speeds back: the ramp from rest and
         * the tick after each step of the windowed F_I (every 100 s); never from capacity. */
        if (o.st.sat_dir[0] != 0) {
            assert_true((o.thr.flags & HF_TM_FLAG_RATE_LIM) != 0U);
            ramp_short++;
        }
    }
    printf("1 MN push: surge short (rate-limited, never over capacity) in %ld of 30000 ticks\n",
           ramp_short);
    const double fi_before = (double)o.st.f_i[0];
    const uint32_t held_before = ctl.pid.n_sat_held;
    L.p.f_env[0] = 3.0e6;
    double fi_at_sat = 0.0, fi_max_abs = 0.0;
    long first_sat = -1;
    for (long k = 0; k < 12000; ++k) {
        o = loop_tick(&L);
        if (o.st.sat_dir[0] != 0 && first_sat < 0) {
            first_sat = k;
            fi_at_sat = (double)o.st.f_i[0];
        }
        if (first_sat >= 0) {
            fi_max_abs = fmax(fi_max_abs, fabs((double)o.st.f_i[0]));
        }
    }
    printf("saturation: F_I surge %.4g N before the 3 MN push, %.4g N at the first saturated "
           "tick (%ld s later), at most %.4g N over the next 20 min; x offset %.1f m; "
           "saturated ticks %u; PID samples held %u\n",
           fi_before, fi_at_sat, first_sat / 10, fi_max_abs, L.p.eta[0],
           (unsigned)o.st.count.alloc_saturated, (unsigned)(ctl.pid.n_sat_held - held_before));
    assert_true(fi_before < -1.0e5); /* F_I had built up against the push */
    assert_true(first_sat >= 0);
    assert_true(o.st.sat_dir[0] < 0); /* short of the negative (astern) demand */
    assert_true(o.st.count.alloc_saturated > 1000U);
    assert_true(ctl.pid.n_sat_held - held_before > 1000U);
    /* Held (to one window's increment at the onset of saturation). */
    assert_true(fi_max_abs <= fabs(fi_at_sat) * 1.02 + 1.0);
    assert_true(L.p.eta[0] > 10.0);
}

/// Two controllers stepped alternately on the same inputs, then one of them reset and replayed:
/// every output bit for bit equal. ready_late applies from tick 2000 on (a failure).
static void deterministic_run(const hf_vessel_t *vp, hf_real_t dt, const hf_real_t sp[3],
                              hf_mask_t ready_late)
{
    static hf_controller_t a, b;
    const hf_vessel_t v = *vp;
    hf_controller_config_t cfg;
    assert_int_equal(hf_controller_config_default(&cfg, &v, dt), HF_OK);
    assert_int_equal(hf_controller_init(&a, &v, &cfg), HF_OK);
    assert_int_equal(hf_controller_init(&b, &v, &cfg), HF_OK);
    static hf_real_t first[4000][8];
    for (int pass = 0; pass < 2; ++pass) {
        rng_s = 31;
        if (pass == 1) {
            hf_controller_reset(&a); /* a reset controller replays the same run */
        }
        assert_int_equal(hf_controller_set_point(&a, sp), HF_OK);
        if (pass == 0) {
            assert_int_equal(hf_controller_set_point(&b, sp), HF_OK);
        }
        for (int k = 0; k < 4000; ++k) {
            hf_controller_input_t in;
            memset(&in, 0, sizeof in);
            for (int j = 0; j < 3; ++j) {
                in.z[j] = (hf_real_t)(0.1 * nrand());
            }
            in.z_valid = (k % 17) != 3;
            in.depth_m = (hf_real_t)(1.0 + 0.05 * nrand());
            in.depth_valid = true;
            in.ready = (k > 2000) ? ready_late : 0x3F;
            hf_controller_output_t oa, ob;
            hf_controller_step(&a, &in, &oa);
            hf_real_t row[8];
            for (int i = 0; i < 6; ++i) {
                row[i] = oa.thr.cmd[i].thrust_N;
            }
            row[6] = oa.st.tau_demand[2];
            row[7] = oa.st.est.eta[0];
            if (pass == 0) {
                hf_controller_step(&b, &in, &ob);
                for (int i = 0; i < 6; ++i) {
                    assert_memory_equal(&oa.thr.cmd[i].thrust_N, &ob.thr.cmd[i].thrust_N,
                                        sizeof(hf_real_t));
                    assert_memory_equal(&oa.thr.cmd[i].angle_rad, &ob.thr.cmd[i].angle_rad,
                                        sizeof(hf_real_t));
                    assert_memory_equal(&oa.thr.cmd[i].speed_rps, &ob.thr.cmd[i].speed_rps,
                                        sizeof(hf_real_t));
                }
                assert_memory_equal(oa.st.tau_demand, ob.st.tau_demand, sizeof oa.st.tau_demand);
                assert_memory_equal(oa.st.est.eta, ob.st.est.eta, sizeof oa.st.est.eta);
                assert_memory_equal(oa.st.f_i, ob.st.f_i, sizeof oa.st.f_i);
                memcpy(first[k], row, sizeof row);
            } else {
                assert_memory_equal(first[k], row, sizeof row);
            }
        }
    }
    /* The run did something: thrust was commanded. */
    assert_true(fabs((double)first[3999][0]) + fabs((double)first[3999][1]) +
                    fabs((double)first[3999][3]) + fabs((double)first[3999][5]) >
                0.0);
}

static void test_controller__deterministic_bit_for_bit(void **state)
{
    (void)state;
    /* ROV (Walsh, depth loop), thruster 3 failing; tanker (minimum power), power group 1
     * (No.1 + No.3) failing. */
    const hf_vessel_t r = hf_test_rov();
    const hf_real_t sp_r[3] = {HF_R(3.0), HF_R(-2.0), HF_R(1.0)};
    deterministic_run(&r, HF_R(0.05), sp_r, 0x3B);
    const hf_vessel_t t = hf_test_tanker();
    const hf_real_t sp_t[3] = {HF_R(130.0), HF_R(8.0), HF_R(0.05)};
    deterministic_run(&t, HF_R(0.1), sp_t, 0x3A);
}

static void test_controller__garbage_inputs_never_give_bad_commands(void **state)
{
    (void)state;
    static hf_controller_t ctl;
    const hf_vessel_t vs[2] = {hf_test_tanker(), hf_test_rov()};
    for (int vi = 0; vi < 2; ++vi) {
        const hf_vessel_t *v = &vs[vi];
        hf_controller_config_t cfg;
        assert_int_equal(hf_controller_config_default(&cfg, v, HF_R(0.1)), HF_OK);
        assert_int_equal(hf_controller_init(&ctl, v, &cfg), HF_OK);
        rng_s = 1234 + (uint64_t)vi;
        const double specials[5] = {NAN, INFINITY, -INFINITY, 1e30, -1e30};
        for (int k = 0; k < 20000; ++k) {
            hf_controller_input_t in;
            memset(&in, 0, sizeof in);
            for (int j = 0; j < 3; ++j) {
                const double u = urand();
                in.z[j] = (hf_real_t)(u < 0.05 ? specials[(int)(urand() * 5) % 5]
                                               : (u < 0.1 ? 1e4 * nrand() : nrand()));
            }
            in.z_valid = urand() < 0.9;
            in.depth_m = (hf_real_t)(urand() < 0.05 ? specials[(int)(urand() * 5) % 5] : nrand());
            in.depth_valid = urand() < 0.9;
            in.ready = (hf_mask_t)(urand() < 0.9 ? 0x3F : (uint32_t)(urand() * 4294967295.0));
            in.angles_valid = urand() < 0.5;
            for (int i = 0; i < 6; ++i) {
                in.angle_rad[i] = (hf_real_t)(urand() < 0.05 ? (double)NAN : 4.0 * nrand());
            }
            if (k % 997 == 0) {
                const hf_real_t sp[3] = {(hf_real_t)(50.0 * nrand()), (hf_real_t)(50.0 * nrand()),
                                         (hf_real_t)(3.0 * nrand())};
                (void)hf_controller_set_point(&ctl, sp);
                (void)hf_controller_set_depth(&ctl, (hf_real_t)nrand());
            }
            if (k % 1999 == 0) {
                const hf_real_t bad[3] = {(hf_real_t)NAN, HF_R(0.0), HF_R(0.0)};
                assert_int_equal(hf_controller_set_point(&ctl, bad), HF_E_ARG);
            }
            hf_controller_output_t o;
            hf_controller_step(&ctl, &in, &o);
            assert_commands_sane(v, &o);
            for (int j = 0; j < 3; ++j) {
                assert_true(hf_isfinite(o.st.est.eta[j]) && hf_isfinite(o.st.ref.eta_d[j]));
            }
        }
        const hf_controller_counters_t *c = &ctl.count;
        printf("%s garbage: missing %u nan %u gated %u reinit %u ready changes %u\n",
               vi == 0 ? "tanker" : "rov", (unsigned)c->meas_missing, (unsigned)c->meas_nan,
               (unsigned)c->meas_gated, (unsigned)c->ekf_reinit, (unsigned)c->ready_changes);
        assert_true(c->meas_nan > 100U && c->meas_missing > 1000U && c->meas_gated > 100U);
    }
}

static void test_controller__zero_commands_until_first_measurement(void **state)
{
    (void)state;
    static hf_controller_t ctl;
    const hf_vessel_t v = hf_test_tanker();
    hf_controller_config_t cfg;
    assert_int_equal(hf_controller_config_default(&cfg, &v, HF_R(0.1)), HF_OK);
    assert_int_equal(hf_controller_init(&ctl, &v, &cfg), HF_OK);
    /* A set point made before any measurement is applied when the estimator starts. */
    const hf_real_t sp[3] = {HF_R(130.0), HF_R(5.0), HF_R(0.0)};
    assert_int_equal(hf_controller_set_point(&ctl, sp), HF_OK);
    hf_controller_input_t in;
    memset(&in, 0, sizeof in);
    in.ready = 0x3F;
    hf_controller_output_t o;
    for (int k = 0; k < 10; ++k) {
        in.z_valid = false;
        hf_controller_step(&ctl, &in, &o);
        assert_false(o.st.ready);
        for (int i = 0; i < 6; ++i) {
            assert_true(o.thr.cmd[i].thrust_N == HF_R(0.0));
        }
    }
    in.z_valid = true;
    for (int k = 0; k < 3000; ++k) {
        hf_controller_step(&ctl, &in, &o);
    }
    assert_true(o.st.ready);
    /* The reference starts at the BLS (120, 0) and moves towards (130, 5). */
    assert_true((double)o.st.ref.eta_d[0] > 120.0 && (double)o.st.ref.eta_d[0] < 130.0);
    assert_true((double)o.st.ref.eta_d[1] > 0.0);
}

/// A DP set-point jump goes through the guidance's rate- and jerk-limited reference model: the
/// demand (PID + feed-forward) changes per tick by a small fraction of the raw PD step
/// kp * jump, and the BLS arrives at the new set point without overshoot. (Without the jerk
/// limit the feed-forward M a_d stepped by 1.02e6 N in one tick here.)
static void test_controller__dp_set_point_jump_gives_no_thrust_spike(void **state)
{
    (void)state;
    static hf_controller_t ctl;
    const hf_vessel_t v = hf_test_tanker();
    hf_controller_config_t cfg;
    assert_int_equal(hf_controller_config_default(&cfg, &v, HF_R(0.1)), HF_OK);
    assert_int_equal(hf_controller_init(&ctl, &v, &cfg), HF_OK);
    rng_s = 99;
    loop_t L = {&v,
                &ctl,
                {{0, 0, 0}, {0, 0, 0}, 0, 0, {0, 0, 0}, {0, 0}, 0},
                0.1,
                {0.05, 0.05, 0.05 * DEG},
                {0.0, 0.0, 0.0},
                2.0 * PI_D / 8.64,
                0.0,
                0x3F};
    const hf_real_t sp0[3] = {HF_R(120.0), HF_R(0.0), HF_R(0.0)};
    assert_int_equal(hf_controller_set_point(&ctl, sp0), HF_OK);
    hf_controller_output_t o, prev;
    double jitter[3] = {0, 0, 0}, step[3] = {0, 0, 0};
    prev = loop_tick(&L);
    for (long k = 1; k < 6000; ++k) { /* 600 s on station */
        o = loop_tick(&L);
        if (k > 3000) {
            for (int j = 0; j < 3; ++j) {
                jitter[j] = fmax(jitter[j],
                                 fabs((double)o.st.tau_demand[j] - (double)prev.st.tau_demand[j]));
            }
        }
        prev = o;
    }
    /* 20 m ahead, 10 m to starboard (earth frame; the tanker heads north). */
    const hf_real_t sp1[3] = {HF_R(140.0), HF_R(10.0), HF_R(0.0)};
    assert_int_equal(hf_controller_set_point(&ctl, sp1), HF_OK);
    double max_over = 0.0;
    const double spd[2] = {140.0, 10.0};
    for (long k = 0; k < 30000; ++k) { /* 3000 s */
        o = loop_tick(&L);
        for (int j = 0; j < 3; ++j) {
            step[j] =
                fmax(step[j], fabs((double)o.st.tau_demand[j] - (double)prev.st.tau_demand[j]));
        }
        max_over = fmax(max_over, L.p.eta[0] + 120.0 * cos(L.p.eta[2]) - spd[0]);
        prev = o;
    }
    const double raw[2] = {(double)v.gains.kp[0] * 20.0, (double)v.gains.kp[1] * 10.0};
    const double e_end = bls_error(&L, spd);
    printf("DP set-point jump 20 m / 10 m: largest per-tick demand change surge %.3g N (raw PD "
           "step %.3g N, on-station jitter %.3g N), sway %.3g N (raw %.3g N, jitter %.3g N); "
           "surge overshoot %.2f m; BLS error after 3000 s %.2f m\n",
           step[0], raw[0], jitter[0], step[1], raw[1], jitter[1], max_over, e_end);
    for (int j = 0; j < 2; ++j) {
        /* No spike: 50x below the raw PD step; the feed-forward M a_d ramps at the guidance's
         * jerk limit (M jerk_max dt per tick) instead of stepping by M a_max. */
        const double ramp = (double)v.mass_diag[j] * (double)cfg.guid.jerk_max[j] * 0.1;
        assert_true(step[j] < 0.02 * raw[j]);
        assert_true(step[j] < 1.5 * ramp + 3.0 * jitter[j]);
    }
    assert_true(max_over < 1.0);
    assert_true(e_end < 1.0);
}

static void test_controller__init_rejects_bad_setups(void **state)
{
    (void)state;
    static hf_controller_t ctl;
    hf_vessel_t v = hf_test_tanker();
    hf_controller_config_t cfg;
    assert_int_equal(hf_controller_config_default(&cfg, &v, HF_R(0.1)), HF_OK);
    assert_int_equal(hf_controller_init(NULL, &v, &cfg), HF_E_ARG);
    assert_int_equal(hf_controller_init(&ctl, NULL, &cfg), HF_E_ARG);
    /* The tanker's T has no Walsh structure. */
    v.alloc_method = HF_ALLOC_WALSH;
    assert_int_equal(hf_controller_init(&ctl, &v, &cfg), HF_E_NOT_WALSH);
    v.alloc_method = HF_ALLOC_AUTO;
    assert_int_equal(hf_controller_init(&ctl, &v, &cfg), HF_OK);
    assert_false((ctl.alloc.method == HF_ALLOC_WALSH));
    /* AUTO on the ROV's X layout picks Walsh; its status says so. */
    {
        hf_vessel_t r = hf_test_rov();
        hf_controller_config_t rc;
        r.alloc_method = HF_ALLOC_AUTO;
        assert_int_equal(hf_controller_config_default(&rc, &r, HF_R(0.05)), HF_OK);
        assert_int_equal(hf_controller_init(&ctl, &r, &rc), HF_OK);
        assert_true((ctl.alloc.method == HF_ALLOC_WALSH));
        hf_controller_input_t ri;
        memset(&ri, 0, sizeof ri);
        ri.z_valid = true;
        ri.ready = 0x3F;
        hf_controller_output_t ro;
        hf_controller_step(&ctl, &ri, &ro);
        assert_true(ro.st.walsh);
    }
    v.gains.kp[1] = HF_R(-1.0);
    assert_int_equal(hf_controller_init(&ctl, &v, &cfg), HF_E_RANGE);
    v = hf_test_tanker();
    cfg.dt_s = HF_R(0.0);
    assert_int_equal(hf_controller_init(&ctl, &v, &cfg), HF_E_RANGE);
    /* A failed init commands zero thrust. */
    hf_controller_input_t in;
    memset(&in, 0, sizeof in);
    in.z_valid = true;
    in.ready = 0x3F;
    hf_controller_output_t o;
    hf_controller_step(&ctl, &in, &o);
    assert_false(o.st.ready);
    assert_true(o.thr.cmd[0].thrust_N == HF_R(0.0));
}

static void
test_controller__slow_ticks_init_without_depth_loop_and_depth_filter_follows(void **state)
{
    (void)state;
    static hf_controller_t ctl;
    /* The tanker at 2 Hz (no depth loop): the defaults init, and any depth filter value is
     * ignored, NaN included. */
    hf_vessel_t v = hf_test_tanker();
    hf_controller_config_t cfg;
    assert_int_equal(hf_controller_config_default(&cfg, &v, HF_R(0.5)), HF_OK);
    assert_true(cfg.depth_filter_s == HF_R(1.0));
    assert_int_equal(hf_controller_init(&ctl, &v, &cfg), HF_OK);
    cfg.depth_filter_s = HF_R(0.1);
    assert_int_equal(hf_controller_init(&ctl, &v, &cfg), HF_OK);
    cfg.depth_filter_s = (hf_real_t)NAN;
    assert_int_equal(hf_controller_init(&ctl, &v, &cfg), HF_OK);
    /* The ROV (depth loop) at 2 Hz: the default becomes 2 ticks; shorter is refused. */
    const hf_vessel_t r = hf_test_rov();
    assert_int_equal(hf_controller_config_default(&cfg, &r, HF_R(0.5)), HF_OK);
    assert_true(cfg.depth_filter_s == HF_R(1.0));
    assert_int_equal(hf_controller_init(&ctl, &r, &cfg), HF_OK);
    cfg.depth_filter_s = HF_R(0.9);
    assert_int_equal(hf_controller_init(&ctl, &r, &cfg), HF_E_RANGE);
    cfg.depth_filter_s = (hf_real_t)NAN;
    assert_int_equal(hf_controller_init(&ctl, &r, &cfg), HF_E_ARG);
    /* At 20 Hz the default stays 0.5 s. */
    assert_int_equal(hf_controller_config_default(&cfg, &r, HF_R(0.05)), HF_OK);
    assert_true(cfg.depth_filter_s == HF_R(0.5));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_controller__tanker_windowed_integral_removes_offset_at_its_rate),
        cmocka_unit_test(test_controller__tanker_with_bias_feedforward_holds_bls),
        cmocka_unit_test(test_controller__rov_tracks_paper_waypoints_with_depth),
        cmocka_unit_test(test_controller__rov_tracks_paper_waypoints_thruster_3_failed),
        cmocka_unit_test(test_controller__failed_thrusters_excluded_in_the_same_tick),
        cmocka_unit_test(test_controller__saturation_holds_the_integral),
        cmocka_unit_test(test_controller__deterministic_bit_for_bit),
        cmocka_unit_test(test_controller__garbage_inputs_never_give_bad_commands),
        cmocka_unit_test(test_controller__zero_commands_until_first_measurement),
        cmocka_unit_test(test_controller__dp_set_point_jump_gives_no_thrust_spike),
        cmocka_unit_test(test_controller__init_rejects_bad_setups),
        cmocka_unit_test(
            test_controller__slow_ticks_init_without_depth_loop_and_depth_filter_follows),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
