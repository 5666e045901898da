/// @file hf_test_vessels.h
/// The two shipped vessels (config/vessels/*.toml: thrusters, power groups, gains: for the tanker
/// [DP-tanker] Table 2 with the file's raised yaw gains) as C builders, for tests and benchmarks
/// that link only the core and cannot read files. One copy, included by
/// tests/core/test_controller.c and tests/bench/bench_control.c. Header-only: every function is
/// static inline. Every number equals what hf_vessel_load gives for the file (thruster names
/// excepted): tests/agreement/test_agreement.cpp compares them and fails on any drift.
#ifndef HF_TEST_VESSELS_H
#define HF_TEST_VESSELS_H

#include <string.h>

#include "hf_vessel.h"

#define HF_TV_DEG (3.14159265358979323846 / 180.0)

static inline void hf_tv_thr(hf_thruster_cfg_t *t, int32_t id, hf_thruster_type_t type, double x,
                             double y, double dir_deg, double fwd, double rev, double k,
                             double amin, double amax, int32_t group)
{
    memset(t, 0, sizeof *t);
    t->id = id;
    t->type = type;
    t->x_m = (hf_real_t)x;
    t->y_m = (hf_real_t)y;
    t->direction_rad = (hf_real_t)(dir_deg * HF_TV_DEG);
    t->max_fwd_N = (hf_real_t)fwd;
    t->max_rev_N = (hf_real_t)rev;
    t->k_thrust_N_s2 = (hf_real_t)k;
    t->angle_min_rad = (hf_real_t)(amin * HF_TV_DEG);
    t->angle_max_rad = (hf_real_t)(amax * HF_TV_DEG);
    t->power_group = group;
}

/* The file's z position and dynamics, converted as the loader does: angle_rate_deg_s -> rad/s
 * (0 where it does not apply), speed_rate_rpm_s -> rev/s^2. */
static inline void hf_tv_dyn(hf_thruster_cfg_t *t, double z, double angle_rate_deg_s,
                             double speed_rate_rpm_s, double time_const_s)
{
    t->z_m = (hf_real_t)z;
    t->angle_rate_rad_s = (hf_real_t)(angle_rate_deg_s * HF_TV_DEG);
    t->speed_rate_rps_s = (hf_real_t)(speed_rate_rpm_s / 60.0);
    t->time_const_s = (hf_real_t)time_const_s;
}

/* Per-axis hull data, gains and guidance limits (surge, sway, yaw). */
static inline void hf_tv_set_axes(hf_vessel_t *v, const double m[3], const double d[3],
                                  const double kp[3], const double kd[3], const double ki[3],
                                  const double vmax[3], const double amax[3])
{
    for (int j = 0; j < 3; ++j) {
        v->mass_diag[j] = (hf_real_t)m[j];
        v->damp_lin[j] = (hf_real_t)d[j];
        v->gains.kp[j] = (hf_real_t)kp[j];
        v->gains.kd[j] = (hf_real_t)kd[j];
        v->gains.ki[j] = (hf_real_t)ki[j];
        v->max_speed[j] = (hf_real_t)vmax[j];
        v->max_accel[j] = (hf_real_t)amax[j];
    }
}

static inline hf_vessel_t hf_test_tanker(void)
{
    hf_vessel_t v;
    memset(&v, 0, sizeof v);
    v.n_thrusters = 6;
    hf_tv_thr(&v.thr[0], 1, HF_THR_TUNNEL, 122, 0, 90, 300e3, 300e3, 2.45e4, 0, 0, 1);
    hf_tv_thr(&v.thr[1], 2, HF_THR_TUNNEL, 116, 0, 90, 300e3, 300e3, 2.45e4, 0, 0, 2);
    hf_tv_thr(&v.thr[2], 3, HF_THR_AZIMUTH, 108, 0, 0, 350e3, 0, 3.9e4, -180, 180, 1);
    hf_tv_thr(&v.thr[3], 4, HF_THR_AZIMUTH, -118, 0, 0, 350e3, 210e3, 3.9e4, -180, 180, 3);
    hf_tv_thr(&v.thr[4], 5, HF_THR_TUNNEL, -126, 0, 90, 250e3, 250e3, 2.0e4, 0, 0, 4);
    hf_tv_thr(&v.thr[5], 6, HF_THR_MAIN_RUDDER, -135, 0, 0, 1500e3, 900e3, 6.7e5, -35, 35, 5);
    hf_tv_dyn(&v.thr[0], 8, 0, 20, 2);
    hf_tv_dyn(&v.thr[1], 8, 0, 20, 2);
    hf_tv_dyn(&v.thr[2], 17, 9, 15, 3);
    hf_tv_dyn(&v.thr[3], 17, 9, 15, 3);
    hf_tv_dyn(&v.thr[4], 8, 0, 20, 2);
    hf_tv_dyn(&v.thr[5], 10, 2.3, 6, 6);
    v.alloc_method = HF_ALLOC_MINPOWER;
    v.length_m = HF_R(278.0);
    v.control_point_m[0] = HF_R(120.0);
    const double m[3] = {1.92e8, 3.10e8, 1.45e12}, d[3] = {1.14e5, 1.34e6, 1.09e10};
    const double kp[3] = {5.1e4, 7.6e4, 7.0e8}, kd[3] = {4.4e6, 6.6e6, 1.86e10};
    const double ki[3] = {5.1e2, 7.6e2, 3.6e6};
    const double vmax[3] = {0.5, 0.3, 0.3 * HF_TV_DEG}, amax[3] = {0.01, 0.005, 0.01 * HF_TV_DEG};
    hf_tv_set_axes(&v, m, d, kp, kd, ki, vmax, amax);
    v.gains.ti_s = HF_R(100.0);
    v.wave_peak_period_s = HF_R(8.64);
    v.wave_damping = HF_R(0.1);
    return v;
}

static inline hf_vessel_t hf_test_rov(void)
{
    hf_vessel_t v;
    memset(&v, 0, sizeof v);
    v.n_thrusters = 6;
    hf_tv_thr(&v.thr[0], 1, HF_THR_FIXED, 0.5, 0.25, 45, 750, 750, 1.2, 0, 0, 1);
    hf_tv_thr(&v.thr[1], 2, HF_THR_FIXED, 0.5, -0.25, -45, 750, 750, 1.2, 0, 0, 2);
    hf_tv_thr(&v.thr[2], 3, HF_THR_FIXED, -0.5, -0.25, -135, 750, 750, 1.2, 0, 0, 3);
    hf_tv_thr(&v.thr[3], 4, HF_THR_FIXED, -0.5, 0.25, 135, 750, 750, 1.2, 0, 0, 4);
    hf_tv_thr(&v.thr[4], 5, HF_THR_VERTICAL, 0.3, 0, 0, 500, 500, 0.8, 0, 0, 5);
    hf_tv_thr(&v.thr[5], 6, HF_THR_VERTICAL, -0.3, 0, 0, 500, 500, 0.8, 0, 0, 6);
    for (int i = 0; i < 6; ++i) {
        hf_tv_dyn(&v.thr[i], 0, 0, 3000, 0.15);
    }
    v.alloc_method = HF_ALLOC_WALSH;
    v.length_m = HF_R(1.5);
    const double m[3] = {120, 180, 25}, d[3] = {793, 2540, 154};
    const double kp[3] = {800, 800, 300}, kd[3] = {600, 700, 120}, ki[3] = {40, 40, 15};
    const double vmax[3] = {1.0, 0.5, 30 * HF_TV_DEG}, amax[3] = {0.2, 0.1, 20 * HF_TV_DEG};
    hf_tv_set_axes(&v, m, d, kp, kd, ki, vmax, amax);
    v.gains.ti_s = HF_R(10.0);
    v.wave_peak_period_s = HF_R(6.0);
    v.wave_damping = HF_R(0.1);
    v.depth.enabled = true;
    v.depth.kp_N_m = HF_R(400.0);
    v.depth.kd_N_s_m = HF_R(300.0);
    v.depth.ki_N_m_s = HF_R(20.0);
    v.depth.mass_kg = HF_R(200.0);
    v.depth.damp_N_s_m = HF_R(100.0);
    v.depth.max_speed_m_s = HF_R(0.3);
    return v;
}

#endif
