/// @file test_thrmap.c
/// Thruster mapping: the bollard-pull law n = sign(F) sqrt(|F|/k) ([DP-tanker] eq. 24-25), azimuth
/// angle atan2 (eq. 18) with reversal instead of a > 90 deg slew, the rudder limits and astern
/// rule of the main propeller, limits and bad input, and the round trip allocator -> mapping ->
/// body forces on the tanker of tests/ref/minpower_ref.h; the command rate limiter (hf_thrlim_t):
/// analytic ramps of speed and angle, a lost thruster zero at once, random sequences.
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hf_math.h"
#include "hf_minpower.h"
#include "hf_thrmap.h"
#include "minpower_ref.h"

#if HF_REAL_IS_FLOAT
#define TOL_REL 1e-5
#else
#define TOL_REL 1e-12
#endif

static const double DEG = 3.14159265358979323846 / 180.0;

static void tanker(hf_vessel_t *v)
{
    memset(v, 0, sizeof(*v));
    v->n_thrusters = MPREF_TANKER_N;
    for (uint32_t i = 0; i < MPREF_TANKER_N; ++i) {
        const mpref_thr_t *t = &mpref_tanker[i];
        hf_thruster_cfg_t *c = &v->thr[i];
        c->id = t->id;
        c->type = (hf_thruster_type_t)t->type;
        c->x_m = (hf_real_t)t->x;
        c->y_m = (hf_real_t)t->y;
        c->direction_rad = (hf_real_t)t->dir;
        c->max_fwd_N = (hf_real_t)t->fwd;
        c->max_rev_N = (hf_real_t)t->rev;
        c->k_thrust_N_s2 = (hf_real_t)t->k;
        c->angle_min_rad = (hf_real_t)t->amin;
        c->angle_max_rad = (hf_real_t)t->amax;
        c->power_group = t->group;
    }
}

static int near(double a, double b, double scale)
{
    return fabs(a - b) <= TOL_REL * scale + 1e-300;
}

static void test_thrmap__speed_follows_thrust_law_with_k(void **state)
{
    (void)state;
    /* No.1 tunnel: k = 2.45e4 N s^2, 300 kN -> sqrt(300e3 / 2.45e4) = 3.4993 rev/s. */
    const double k = 2.45e4;
    const double f[5] = {300e3, -300e3, 1.0, 0.0, 12345.6};
    for (int i = 0; i < 5; ++i) {
        const double n = (double)hf_thrmap_speed_rps((hf_real_t)f[i], (hf_real_t)k);
        const double ref = (f[i] < 0 ? -1.0 : 1.0) * sqrt(fabs(f[i]) / k);
        assert_true(near(n, ref, fabs(ref) + 1e-9));
        /* Round trip through thrust = k n |n|. */
        const double back = (double)hf_thrmap_thrust_N((hf_real_t)n, (hf_real_t)k);
        assert_true(near(back, f[i], fabs(f[i]) + 1e-3));
    }
    assert_true(hf_thrmap_speed_rps(HF_R(1.0e5), HF_R(0.0)) == HF_R(0.0));
    assert_true(hf_thrmap_speed_rps((hf_real_t)NAN, HF_R(1.0)) == HF_R(0.0));
    assert_true(hf_thrmap_thrust_N((hf_real_t)INFINITY, HF_R(1.0)) == HF_R(0.0));
}

static void test_thrmap__azimuth_reverses_instead_of_180_deg_slew(void **state)
{
    (void)state;
    hf_vessel_t v;
    tanker(&v);
    hf_thr_cmd_t c;
    /* No.4 (210 kN reverse), pointing ahead, asked to push astern with 100 kN. */
    hf_thrmap_one(&v.thr[3], HF_R(-1.0e5), HF_R(0.0), HF_R(0.0), &c);
    assert_true((c.flags & HF_TM_FLAG_REVERSED) != 0U);
    assert_true(fabs((double)c.angle_rad) < 1e-6);
    assert_true(near((double)c.thrust_N, -1.0e5, 1.0e5));
    assert_true(near((double)c.speed_rps, -sqrt(1.0e5 / 3.9e4), 1.0));
    /* 120 deg away: reversed command at -60 deg (slew of 60 instead of 120). */
    hf_thrmap_one(&v.thr[3], (hf_real_t)(1.0e5 * cos(120 * DEG)),
                  (hf_real_t)(1.0e5 * sin(120 * DEG)), HF_R(0.0), &c);
    assert_true((c.flags & HF_TM_FLAG_REVERSED) != 0U);
    assert_true(fabs((double)c.angle_rad + 60 * DEG) < 1e-5);
    assert_true(c.thrust_N < HF_R(0.0));
    /* 80 deg away: no reversal, angle = atan2 ([DP-tanker] eq. 18). */
    hf_thrmap_one(&v.thr[3], (hf_real_t)(1.0e5 * cos(80 * DEG)), (hf_real_t)(1.0e5 * sin(80 * DEG)),
                  HF_R(0.0), &c);
    assert_true((c.flags & HF_TM_FLAG_REVERSED) == 0U);
    assert_true(fabs((double)c.angle_rad - 80 * DEG) < 1e-5);
    assert_true(near((double)c.thrust_N, 1.0e5, 1.0e5));
    /* No.3 cannot reverse: it slews to 180 deg with positive thrust. */
    hf_thrmap_one(&v.thr[2], HF_R(-1.0e5), HF_R(0.0), HF_R(0.0), &c);
    assert_true((c.flags & HF_TM_FLAG_REVERSED) == 0U);
    assert_true(fabs(fabs((double)c.angle_rad) - 180 * DEG) < 1e-5);
    assert_true(c.thrust_N > HF_R(0.0));
    /* No.4 asked for more than its reverse rating: slews, keeps the full forward thrust. */
    hf_thrmap_one(&v.thr[3], HF_R(-3.0e5), HF_R(0.0), HF_R(0.0), &c);
    assert_true((c.flags & HF_TM_FLAG_REVERSED) == 0U);
    assert_true(near((double)c.thrust_N, 3.0e5, 3.0e5));
    /* Already pointing astern (current angle 170 deg): no reversal, small slew. */
    hf_thrmap_one(&v.thr[3], HF_R(-1.0e5), HF_R(0.0), (hf_real_t)(170 * DEG), &c);
    assert_true((c.flags & HF_TM_FLAG_REVERSED) == 0U);
    assert_true(c.thrust_N > HF_R(0.0));
}

static void test_thrmap__main_rudder_limits_and_astern_amidships(void **state)
{
    (void)state;
    hf_vessel_t v;
    tanker(&v);
    hf_thr_cmd_t c;
    const hf_thruster_cfg_t *m6 = &v.thr[5];
    /* 20 deg inside the +-35 deg rudder: angle = atan2, thrust = magnitude. */
    hf_thrmap_one(m6, (hf_real_t)(8.0e5 * cos(20 * DEG)), (hf_real_t)(8.0e5 * sin(20 * DEG)),
                  HF_R(0.0), &c);
    assert_true(fabs((double)c.angle_rad - 20 * DEG) < 1e-5);
    assert_true(near((double)c.thrust_N, 8.0e5, 8.0e5));
    assert_int_equal(c.flags, 0);
    /* 45 deg: clamped to the rudder limit. */
    hf_thrmap_one(m6, HF_R(7.0e5), HF_R(7.0e5), HF_R(0.0), &c);
    assert_true(fabs((double)c.angle_rad - 35 * DEG) < 1e-5);
    assert_true((c.flags & HF_TM_FLAG_ANGLE_LIM) != 0U);
    /* Beyond the forward rating: clamped to 1500 kN. */
    hf_thrmap_one(m6, HF_R(2.0e6), HF_R(0.0), HF_R(0.0), &c);
    assert_true(near((double)c.thrust_N, 1.5e6, 1.5e6));
    assert_true((c.flags & HF_TM_FLAG_CLAMPED) != 0U);
    assert_true(near((double)c.speed_rps, sqrt(1.5e6 / 6.7e5), 1.0));
    /* Astern: thrust along the shaft only, rudder amidships, negative shaft speed. */
    hf_thrmap_one(m6, HF_R(-5.0e5), HF_R(2.0e5), HF_R(0.3), &c);
    assert_true((c.flags & HF_TM_FLAG_ASTERN) != 0U);
    assert_true(c.angle_rad == HF_R(0.0));
    assert_true(near((double)c.thrust_N, -5.0e5, 5.0e5));
    assert_true(c.speed_rps < HF_R(0.0));
    /* Astern beyond the 900 kN rating. */
    hf_thrmap_one(m6, HF_R(-1.2e6), HF_R(0.0), HF_R(0.0), &c);
    assert_true(near((double)c.thrust_N, -9.0e5, 9.0e5));
    assert_true((c.flags & HF_TM_FLAG_CLAMPED) != 0U);
}

static void test_thrmap__tunnel_limits_by_sign(void **state)
{
    (void)state;
    hf_thruster_cfg_t t;
    memset(&t, 0, sizeof t);
    t.type = HF_THR_TUNNEL;
    t.direction_rad = (hf_real_t)(90 * DEG);
    t.max_fwd_N = HF_R(3.0e5);
    t.max_rev_N = HF_R(2.0e5);
    t.k_thrust_N_s2 = HF_R(2.45e4);
    hf_thr_cmd_t c;
    hf_thrmap_one(&t, HF_R(3.5e5), HF_R(0.0), HF_R(0.0), &c);
    assert_true(near((double)c.thrust_N, 3.0e5, 3.0e5));
    assert_true((c.flags & HF_TM_FLAG_CLAMPED) != 0U);
    hf_thrmap_one(&t, HF_R(-2.5e5), HF_R(0.0), HF_R(0.0), &c);
    assert_true(near((double)c.thrust_N, -2.0e5, 2.0e5));
    assert_true(c.speed_rps < HF_R(0.0));
    hf_thrmap_one(&t, HF_R(-1.0e5), HF_R(0.0), HF_R(0.0), &c);
    assert_int_equal(c.flags, 0);
    assert_true(c.angle_rad == HF_R(0.0));
}

static void test_thrmap__azimuth_sector_is_respected(void **state)
{
    (void)state;
    hf_thruster_cfg_t t;
    memset(&t, 0, sizeof t);
    t.type = HF_THR_AZIMUTH;
    t.max_fwd_N = HF_R(3.0e5);
    t.max_rev_N = HF_R(0.0);
    t.k_thrust_N_s2 = HF_R(3.9e4);
    t.angle_min_rad = (hf_real_t)(-60 * DEG);
    t.angle_max_rad = (hf_real_t)(60 * DEG);
    hf_thr_cmd_t c;
    hf_thrmap_one(&t, HF_R(0.0), HF_R(1.0e5), HF_R(0.0), &c); /* wants 90 deg */
    assert_true(fabs((double)c.angle_rad - 60 * DEG) < 1e-5);
    assert_true((c.flags & HF_TM_FLAG_ANGLE_LIM) != 0U);
    /* With reverse available, 180 deg is reached by reversing at 0 deg, inside the sector. */
    t.max_rev_N = HF_R(2.0e5);
    hf_thrmap_one(&t, HF_R(-1.0e5), HF_R(0.0), HF_R(0.0), &c);
    assert_true(fabs((double)c.angle_rad) < 1e-6);
    assert_true(c.thrust_N < HF_R(0.0));
}

static void test_thrmap__non_finite_force_gives_zero_command(void **state)
{
    (void)state;
    hf_vessel_t v;
    tanker(&v);
    hf_thr_cmd_t c;
    for (uint32_t i = 0; i < MPREF_TANKER_N; ++i) {
        hf_thrmap_one(&v.thr[i], (hf_real_t)NAN, HF_R(1.0), HF_R(0.2), &c);
        assert_true((c.flags & HF_TM_FLAG_BAD_INPUT) != 0U);
        assert_true(c.thrust_N == HF_R(0.0) && c.speed_rps == HF_R(0.0));
        assert_true(isfinite((double)c.angle_rad));
        hf_thrmap_one(&v.thr[i], HF_R(1.0), (hf_real_t)INFINITY, (hf_real_t)NAN, &c);
        assert_true(isfinite((double)c.angle_rad));
        assert_true(isfinite((double)c.thrust_N));
    }
}

static uint64_t rng_state = 0x243F6A8885A308D3ULL;
static double urand(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (double)((rng_state * 2685821657736338717ULL) >> 11) * (1.0 / 9007199254740992.0);
}

static void test_thrmap__random_forces_give_finite_commands_within_limits(void **state)
{
    (void)state;
    hf_vessel_t v;
    tanker(&v);
    hf_thrmap_t tm;
    hf_thrmap_output_t out;
    assert_int_equal(hf_thrmap_init(&tm, &v), HF_OK);
    hf_real_t f[HF_MAX_GEN];
    hf_real_t now[HF_MAX_THRUSTERS];
    const double specials[4] = {NAN, INFINITY, -INFINITY, 1e30};
    for (uint32_t k = 0; k < 20000; ++k) {
        for (uint32_t j = 0; j < HF_MAX_GEN; ++j) {
            f[j] = (hf_real_t)((2.0 * urand() - 1.0) * 3.0e6);
            if (urand() < 0.01) {
                f[j] = (hf_real_t)specials[(uint32_t)(urand() * 4.0) & 3U];
            }
        }
        for (uint32_t i = 0; i < HF_MAX_THRUSTERS; ++i) {
            now[i] = (hf_real_t)((2.0 * urand() - 1.0) * 4.0);
        }
        hf_thrmap_step(&tm, f, now, &out);
        for (uint32_t i = 0; i < MPREF_TANKER_N; ++i) {
            const hf_thr_cmd_t *c = &out.cmd[i];
            const hf_thruster_cfg_t *t = &v.thr[i];
            assert_true(isfinite((double)c->thrust_N) && isfinite((double)c->angle_rad) &&
                        isfinite((double)c->speed_rps));
            assert_true(c->thrust_N <= t->max_fwd_N && c->thrust_N >= -t->max_rev_N);
            assert_true(c->angle_rad >= t->angle_min_rad - HF_R(1e-6) || t->type == HF_THR_TUNNEL);
            assert_true(c->angle_rad <= t->angle_max_rad + HF_R(1e-6) || t->type == HF_THR_TUNNEL);
            const double nmax = sqrt((double)t->max_fwd_N / (double)t->k_thrust_N_s2);
            assert_true(fabs((double)c->speed_rps) <= nmax * (1.0 + 1e-6));
            assert_true((c->speed_rps >= HF_R(0.0)) == (c->thrust_N >= HF_R(0.0)) ||
                        c->thrust_N == HF_R(0.0));
        }
    }
    assert_int_equal(tm.err.steps, 20000);
    assert_true(tm.err.bad_input > 0U && tm.err.clamped > 0U && tm.err.reversed > 0U);
}

static void test_thrmap__allocator_output_round_trips_to_body_forces(void **state)
{
    (void)state;
    hf_vessel_t v;
    tanker(&v);
    hf_minpower_t mp;
    hf_minpower_output_t ao;
    hf_thrmap_t tm;
    hf_thrmap_output_t out;
    assert_int_equal(hf_minpower_init(&mp, &v, NULL), HF_OK);
    assert_int_equal(hf_thrmap_init(&tm, &v), HF_OK);
    hf_real_t now[HF_MAX_THRUSTERS] = {0};
    uint32_t n = 0;
    for (uint32_t k = 0; k < 2000; ++k) {
        const hf_real_t tau[3] = {(hf_real_t)((2.0 * urand() - 1.0) * 1.5e6),
                                  (hf_real_t)((2.0 * urand() - 1.0) * 1.0e6),
                                  (hf_real_t)((2.0 * urand() - 1.0) * 1.2e8)};
        hf_minpower_step(&mp, tau, 0x3FU, &ao);
        hf_thrmap_step(&tm, ao.f, now, &out);
        /* Rebuild the body forces from the commands: the mapping must not change them. */
        double tau_back[3] = {0.0, 0.0, 0.0};
        for (uint32_t i = 0; i < MPREF_TANKER_N; ++i) {
            const hf_thruster_cfg_t *t = &v.thr[i];
            const hf_thr_cmd_t *c = &out.cmd[i];
            assert_true((c->flags & (HF_TM_FLAG_CLAMPED | HF_TM_FLAG_BAD_INPUT)) == 0U);
            const double a =
                (double)t->direction_rad + (t->type == HF_THR_TUNNEL ? 0.0 : (double)c->angle_rad);
            const double fx = (double)c->thrust_N * cos(a);
            const double fy = (double)c->thrust_N * sin(a);
            tau_back[0] += fx;
            tau_back[1] += fy;
            tau_back[2] += (double)t->x_m * fy - (double)t->y_m * fx;
            now[i] = c->angle_rad; /* the commanded angle becomes the current one */
        }
        for (uint32_t r = 0; r < 3; ++r) {
            const double scale = r == 2 ? 2.0e8 : 1.5e6;
            assert_true(fabs(tau_back[r] - (double)ao.tau_achieved[r]) <= 1e3 * TOL_REL * scale);
        }
        ++n;
    }
    assert_int_equal(n, 2000);
}

static void test_thrmap__init_rejects_bad_thruster_data(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_thrmap_t tm;
    tanker(&v);
    assert_int_equal(hf_thrmap_init(NULL, &v), HF_E_ARG);
    v.thr[2].k_thrust_N_s2 = HF_R(0.0);
    assert_int_equal(hf_thrmap_init(&tm, &v), HF_E_RANGE);
    tanker(&v);
    v.thr[5].angle_min_rad = HF_R(1.0);
    v.thr[5].angle_max_rad = HF_R(-1.0);
    assert_int_equal(hf_thrmap_init(&tm, &v), HF_E_RANGE);
    tanker(&v);
    v.thr[0].max_rev_N = HF_R(-1.0);
    assert_int_equal(hf_thrmap_init(&tm, &v), HF_E_RANGE);
    tanker(&v);
    assert_int_equal(hf_thrmap_init(&tm, &v), HF_OK);
}

/* Rates for the limiter tests: 0.2 rev/s^2 and 10 deg/s, ticks of 0.1 s. */
static const double RL_SPEED = 0.2, RL_ANGLE_DEG = 10.0, RL_DT = 0.1;

static void tanker_rates(hf_vessel_t *v)
{
    tanker(v);
    for (uint32_t i = 0; i < v->n_thrusters; ++i) {
        v->thr[i].speed_rate_rps_s = (hf_real_t)RL_SPEED;
        v->thr[i].angle_rate_rad_s = (hf_real_t)(RL_ANGLE_DEG * DEG);
    }
}

/* Command out.cmd[i] = the mapping of (fx, fy) for every thruster. */
static void map_all(const hf_vessel_t *v, const double fx[6], const double fy[6],
                    hf_thrmap_output_t *out)
{
    out->n = v->n_thrusters;
    out->flags = 0;
    for (uint32_t i = 0; i < v->n_thrusters; ++i) {
        hf_thrmap_one(&v->thr[i], (hf_real_t)fx[i], (hf_real_t)fy[i], HF_R(0.0), &out->cmd[i]);
        out->flags |= out->cmd[i].flags;
    }
}

static void test_thrmap__rate_limit_step_demand_ramps_at_exactly_the_rate(void **state)
{
    (void)state;
    hf_vessel_t v;
    tanker_rates(&v);
    hf_thrlim_t lim;
    assert_int_equal(hf_thrlim_init(&lim, &v, (hf_real_t)RL_DT), HF_OK);
    /* Step demand from rest: tunnel No.1 full ahead (300 kN, n = 3.4993 rev/s), azimuth No.3
     * 200 kN at +90 deg, rudder No.6 500 kN at -30 deg (fy = 500 kN sin(-30 deg)). */
    const double a6 = -30.0 * DEG;
    const double fx[6] = {300e3, 0.0, 0.0, 0.0, 0.0, 500e3 * cos(a6)};
    const double fy[6] = {0.0, 0.0, 200e3, 0.0, 0.0, 500e3 * sin(a6)};
    const double n_t[3] = {sqrt(300e3 / 24500.0), sqrt(200e3 / 39000.0), sqrt(500e3 / 670000.0)};
    const double a_t[3] = {0.0, 90.0 * DEG, a6};
    const uint32_t idx[3] = {0, 2, 5};
    const double k[3] = {24500.0, 39000.0, 670000.0};
    const double dn = RL_SPEED * RL_DT, da = RL_ANGLE_DEG * DEG * RL_DT;
    hf_thrmap_output_t out;
    for (int t = 1; t <= 200; ++t) {
        map_all(&v, fx, fy, &out);
        hf_thrlim_step(&lim, 0x3F, &out);
        bool any = false;
        for (int q = 0; q < 3; ++q) {
            const hf_thr_cmd_t *c = &out.cmd[idx[q]];
            /* Analytic ramp: n(t) = min(t dn, n_target), angle(t) = sign min(t da, |a|). */
            const double n = fmin(t * dn, n_t[q]);
            const double a = copysign(fmin(t * da, fabs(a_t[q])), a_t[q]);
            assert_true(near((double)c->speed_rps, n, 4.0));
            assert_true(near((double)c->angle_rad, a, 4.0));
            assert_true(near((double)c->thrust_N, k[q] * n * n, 1.5e6));
            const bool held = t * dn < n_t[q] - 1e-9 || t * da < fabs(a_t[q]) - 1e-9;
            assert_int_equal((c->flags & HF_TM_FLAG_RATE_LIM) != 0U, held);
            any = any || held;
        }
        assert_int_equal((out.flags & HF_TM_FLAG_RATE_LIM) != 0U, any);
        if (t == 18) {
            printf("rate limit: tunnel 1.8 s after the step %.4f rev/s (target %.4f), azimuth "
                   "%.2f deg (target 90), rudder %.2f deg\n",
                   (double)out.cmd[0].speed_rps, n_t[0], (double)out.cmd[2].angle_rad / DEG,
                   (double)out.cmd[5].angle_rad / DEG);
        }
    }
    /* Reached: the mapping's own command, bit for bit. */
    hf_thrmap_output_t ref;
    map_all(&v, fx, fy, &ref);
    for (int q = 0; q < 3; ++q) {
        assert_true(out.cmd[idx[q]].speed_rps == ref.cmd[idx[q]].speed_rps);
        assert_true(out.cmd[idx[q]].thrust_N == ref.cmd[idx[q]].thrust_N);
        assert_true(out.cmd[idx[q]].angle_rad == ref.cmd[idx[q]].angle_rad);
    }
    /* A full-rotation azimuth goes the shorter way: 90 -> -150 deg passes through 180. */
    const double fx2[6] = {300e3, 0.0, 200e3 * cos(-150.0 * DEG), 0.0, 0.0, 500e3 * cos(a6)};
    const double fy2[6] = {0.0, 0.0, 200e3 * sin(-150.0 * DEG), 0.0, 0.0, 500e3 * sin(a6)};
    map_all(&v, fx2, fy2, &out);
    assert_true(fabs((double)out.cmd[2].angle_rad - -150.0 * DEG) < 1e-5);
    hf_thrlim_step(&lim, 0x3F, &out);
    assert_true(near((double)out.cmd[2].angle_rad, 90.0 * DEG + da, 4.0));
}

static void test_thrmap__rate_limit_not_ready_thruster_is_zero_at_once(void **state)
{
    (void)state;
    hf_vessel_t v;
    tanker_rates(&v);
    hf_thrlim_t lim;
    assert_int_equal(hf_thrlim_init(&lim, &v, (hf_real_t)RL_DT), HF_OK);
    const double fx[6] = {300e3, 300e3, 0.0, 0.0, 0.0, 0.0};
    const double fy[6] = {0.0, 0.0, 200e3, 0.0, 0.0, 0.0};
    hf_thrmap_output_t out;
    for (int t = 0; t < 300; ++t) {
        map_all(&v, fx, fy, &out);
        hf_thrlim_step(&lim, 0x3F, &out);
    }
    assert_true(out.cmd[0].speed_rps > HF_R(3.0) && out.cmd[2].speed_rps > HF_R(2.0));
    const hf_real_t a2 = out.cmd[2].angle_rad;
    /* No.1 and No.3 lost: zero thrust and speed in this very tick, No.3's angle held; No.2
     * keeps its command. */
    map_all(&v, fx, fy, &out);
    hf_thrlim_step(&lim, 0x3F & ~0x5U, &out);
    assert_true(out.cmd[0].thrust_N == HF_R(0.0) && out.cmd[0].speed_rps == HF_R(0.0));
    assert_true(out.cmd[2].thrust_N == HF_R(0.0) && out.cmd[2].speed_rps == HF_R(0.0));
    assert_true(out.cmd[2].angle_rad == a2);
    assert_true(out.cmd[1].speed_rps > HF_R(3.0));
    /* Back: it ramps from rest. */
    map_all(&v, fx, fy, &out);
    hf_thrlim_step(&lim, 0x3F, &out);
    assert_true(near((double)out.cmd[0].speed_rps, RL_SPEED * RL_DT, 1.0));
    assert_true((out.cmd[0].flags & HF_TM_FLAG_RATE_LIM) != 0U);
}

static void test_thrmap__rate_limit_random_sequences_never_exceed_rate_or_rating(void **state)
{
    (void)state;
    hf_vessel_t v;
    tanker_rates(&v);
    /* Faster shaft rates on some, so that both limited and free ticks occur. */
    v.thr[1].speed_rate_rps_s = HF_R(5.0);
    v.thr[3].angle_rate_rad_s = HF_R(3.0);
    hf_thrmap_t tm;
    hf_thrlim_t lim;
    assert_int_equal(hf_thrmap_init(&tm, &v), HF_OK);
    assert_int_equal(hf_thrlim_init(&lim, &v, (hf_real_t)RL_DT), HF_OK);
    hf_real_t f[HF_MAX_GEN];
    hf_real_t prev_n[HF_MAX_THRUSTERS] = {0}, prev_a[HF_MAX_THRUSTERS] = {0};
    hf_thrmap_output_t out;
    uint32_t free_ticks = 0, lost = 0;
    for (uint32_t k = 0; k < 20000; ++k) {
        for (uint32_t j = 0; j < HF_MAX_GEN; ++j) {
            f[j] = (hf_real_t)((2.0 * urand() - 1.0) * 2.0e6);
            if (urand() < 0.005) {
                f[j] = (hf_real_t)NAN;
            }
        }
        hf_thr_mask_t ready = 0x3F;
        if (urand() < 0.05) {
            ready &= ~(1U << (uint32_t)(urand() * 6.0));
        }
        hf_thrmap_step(&tm, f, prev_a, &out);
        hf_thrlim_step(&lim, ready, &out);
        for (uint32_t i = 0; i < MPREF_TANKER_N; ++i) {
            const hf_thr_cmd_t *c = &out.cmd[i];
            const hf_thruster_cfg_t *t = &v.thr[i];
            assert_true(isfinite((double)c->thrust_N) && isfinite((double)c->angle_rad) &&
                        isfinite((double)c->speed_rps));
            assert_true(c->thrust_N <= t->max_fwd_N && c->thrust_N >= -t->max_rev_N);
            if (t->type != HF_THR_TUNNEL) {
                assert_true(c->angle_rad >= t->angle_min_rad && c->angle_rad <= t->angle_max_rad);
            }
            const double kk = (double)t->k_thrust_N_s2, n = (double)c->speed_rps;
            assert_true(near((double)c->thrust_N, kk * n * fabs(n), (double)t->max_fwd_N));
            if (((ready >> i) & 1U) == 0U) {
                assert_true(c->speed_rps == HF_R(0.0) && c->thrust_N == HF_R(0.0));
                lost++;
            } else {
                const double dn = fabs(n - (double)prev_n[i]);
                assert_true(dn <= (double)t->speed_rate_rps_s * RL_DT * (1.0 + 1e-6));
                double da = (double)c->angle_rad - (double)prev_a[i];
                if (t->type == HF_THR_AZIMUTH) {
                    da = remainder(da, 2.0 * 3.14159265358979323846);
                }
                assert_true(fabs(da) <= (double)t->angle_rate_rad_s * RL_DT * (1.0 + 1e-5));
                free_ticks += (c->flags & HF_TM_FLAG_RATE_LIM) == 0U;
            }
            prev_n[i] = c->speed_rps;
            prev_a[i] = c->angle_rad;
        }
    }
    assert_true(free_ticks > 0U && lost > 0U && lim.limited > 0U);
}

static void test_thrmap__rate_limit_init_rejects_bad_rates(void **state)
{
    (void)state;
    hf_vessel_t v;
    hf_thrlim_t lim;
    tanker_rates(&v);
    assert_int_equal(hf_thrlim_init(NULL, &v, HF_R(0.1)), HF_E_ARG);
    assert_int_equal(hf_thrlim_init(&lim, &v, HF_R(0.0)), HF_E_ARG);
    assert_int_equal(hf_thrlim_init(&lim, &v, (hf_real_t)NAN), HF_E_ARG);
    v.thr[0].speed_rate_rps_s = HF_R(0.0);
    assert_int_equal(hf_thrlim_init(&lim, &v, HF_R(0.1)), HF_E_RANGE);
    tanker_rates(&v);
    v.thr[2].angle_rate_rad_s = (hf_real_t)NAN;
    assert_int_equal(hf_thrlim_init(&lim, &v, HF_R(0.1)), HF_E_RANGE);
    tanker_rates(&v);
    v.thr[0].angle_rate_rad_s = HF_R(0.0); /* a tunnel has no angle rate */
    assert_int_equal(hf_thrlim_init(&lim, &v, HF_R(0.1)), HF_OK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_thrmap__speed_follows_thrust_law_with_k),
        cmocka_unit_test(test_thrmap__azimuth_reverses_instead_of_180_deg_slew),
        cmocka_unit_test(test_thrmap__main_rudder_limits_and_astern_amidships),
        cmocka_unit_test(test_thrmap__tunnel_limits_by_sign),
        cmocka_unit_test(test_thrmap__azimuth_sector_is_respected),
        cmocka_unit_test(test_thrmap__non_finite_force_gives_zero_command),
        cmocka_unit_test(test_thrmap__random_forces_give_finite_commands_within_limits),
        cmocka_unit_test(test_thrmap__allocator_output_round_trips_to_body_forces),
        cmocka_unit_test(test_thrmap__init_rejects_bad_thruster_data),
        cmocka_unit_test(test_thrmap__rate_limit_step_demand_ramps_at_exactly_the_rate),
        cmocka_unit_test(test_thrmap__rate_limit_not_ready_thruster_is_zero_at_once),
        cmocka_unit_test(test_thrmap__rate_limit_random_sequences_never_exceed_rate_or_rating),
        cmocka_unit_test(test_thrmap__rate_limit_init_rejects_bad_rates),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
