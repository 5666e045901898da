/// @file hf_cortex_image.c
/// A bare-metal link image of the core: static state, every module's init and step reached from
/// main(), vessels given as constant initialisers (no file I/O on a microcontroller). It never runs
/// on a board; it exists so that the linker resolves exactly what the core needs, and tools/test
/// reads its size (text/data/bss = flash and static RAM) and checks that no heap or stdio symbol
/// is linked in. The numbers mirror config/vessels/*.toml (SI, radians).
#include "hf_controller.h"

static hf_real_t deg(hf_real_t d)
{
    return d * HF_R(0.017453292519943295);
}

static hf_thruster_cfg_t tunnel(int32_t id, hf_real_t x_m, hf_real_t fmax_N, hf_real_t k, int32_t g)
{
    hf_thruster_cfg_t t = {0};
    t.id = id;
    t.type = HF_THR_TUNNEL;
    t.x_m = x_m;
    t.direction_rad = deg(HF_R(90.0));
    t.max_fwd_N = fmax_N;
    t.max_rev_N = fmax_N;
    t.k_thrust_N_s2 = k;
    t.speed_rate_rps_s = HF_R(0.33);
    t.time_const_s = HF_R(2.0);
    t.power_group = g;
    return t;
}

static hf_thruster_cfg_t rotating(int32_t id, hf_thruster_type_t type, hf_real_t x_m,
                                  hf_real_t fwd_N, hf_real_t rev_N, hf_real_t k, hf_real_t lim_deg,
                                  int32_t g)
{
    hf_thruster_cfg_t t = {0};
    t.id = id;
    t.type = type;
    t.x_m = x_m;
    t.max_fwd_N = fwd_N;
    t.max_rev_N = rev_N;
    t.k_thrust_N_s2 = k;
    t.angle_min_rad = -deg(lim_deg);
    t.angle_max_rad = deg(lim_deg);
    t.angle_rate_rad_s = deg(HF_R(9.0));
    t.speed_rate_rps_s = HF_R(0.25);
    t.time_const_s = HF_R(3.0);
    t.power_group = g;
    return t;
}

static hf_vessel_t g_tanker;
static hf_vessel_t g_rov;
static hf_controller_t g_ctl_tanker;
static hf_controller_t g_ctl_rov;
static hf_controller_config_t g_cfg;
static hf_controller_input_t g_in;
static hf_controller_output_t g_out;
static hf_cfgmat_t g_rov_cm;
static hf_walsh_t g_walsh;
static hf_walsh_q31_output_t g_q31_out;
volatile int32_t g_sink;

/* Per-axis vessel data in the order mass, damping, kp, kd, ki, max speed, max acceleration. */
static void set_axes(hf_vessel_t *v, const hf_real_t *const rows[7])
{
    hf_real_t *const dst[7] = {v->mass_diag, v->damp_lin,  v->gains.kp, v->gains.kd,
                               v->gains.ki,  v->max_speed, v->max_accel};
    for (uint32_t r = 0; r < 7U; ++r) {
        for (uint32_t j = 0; j < HF_DOF; ++j) {
            dst[r][j] = rows[r][j];
        }
    }
}

static void make_tanker(hf_vessel_t *v)
{
    v->n_thrusters = 6;
    v->thr[0] = tunnel(1, HF_R(122.0), HF_R(300e3), HF_R(2.45e4), 1);
    v->thr[1] = tunnel(2, HF_R(116.0), HF_R(300e3), HF_R(2.45e4), 2);
    v->thr[2] = rotating(3, HF_THR_AZIMUTH, HF_R(108.0), HF_R(350e3), HF_R(0.0), HF_R(3.9e4),
                         HF_R(180.0), 1);
    v->thr[3] = rotating(4, HF_THR_AZIMUTH, HF_R(-118.0), HF_R(350e3), HF_R(210e3), HF_R(3.9e4),
                         HF_R(180.0), 3);
    v->thr[4] = tunnel(5, HF_R(-126.0), HF_R(250e3), HF_R(2.0e4), 4);
    v->thr[5] = rotating(6, HF_THR_MAIN_RUDDER, HF_R(-135.0), HF_R(1500e3), HF_R(900e3),
                         HF_R(6.7e5), HF_R(35.0), 5);
    v->thr[5].angle_rate_rad_s = deg(HF_R(2.3));
    v->alloc_method = HF_ALLOC_MINPOWER;
    v->length_m = HF_R(278.0);
    v->control_point_m[0] = HF_R(120.0);
    const hf_real_t mass[HF_DOF] = {HF_R(1.92e8), HF_R(3.10e8), HF_R(1.45e12)};
    const hf_real_t damp[HF_DOF] = {HF_R(1.0e6), HF_R(4.0e6), HF_R(1.0e10)};
    const hf_real_t kp[HF_DOF] = {HF_R(5.1e4), HF_R(7.6e4), HF_R(3.5e8)};
    const hf_real_t kd[HF_DOF] = {HF_R(4.4e6), HF_R(6.6e6), HF_R(3.1e9)};
    const hf_real_t ki[HF_DOF] = {HF_R(5.1e2), HF_R(7.6e2), HF_R(3.6e6)};
    const hf_real_t vmax[HF_DOF] = {HF_R(0.5), HF_R(0.3), deg(HF_R(0.3))};
    const hf_real_t amax[HF_DOF] = {HF_R(0.01), HF_R(0.005), deg(HF_R(0.01))};
    set_axes(v, (const hf_real_t *const[7]){mass, damp, kp, kd, ki, vmax, amax});
    v->gains.ti_s = HF_R(100.0);
    v->wave_peak_period_s = HF_R(8.64);
    v->wave_damping = HF_R(0.1);
}

static void make_rov(hf_vessel_t *v)
{
    static const hf_real_t pos[4][2] = {{HF_R(0.5), HF_R(0.25)},
                                        {HF_R(0.5), HF_R(-0.25)},
                                        {HF_R(-0.5), HF_R(-0.25)},
                                        {HF_R(-0.5), HF_R(0.25)}};
    static const hf_real_t dir_deg[4] = {HF_R(45.0), HF_R(-45.0), HF_R(-135.0), HF_R(135.0)};
    v->n_thrusters = 6;
    for (uint32_t i = 0; i < 4U; ++i) {
        hf_thruster_cfg_t *t = &v->thr[i];
        t->id = (int32_t)i + 1;
        t->type = HF_THR_FIXED;
        t->x_m = pos[i][0];
        t->y_m = pos[i][1];
        t->direction_rad = deg(dir_deg[i]);
        t->max_fwd_N = HF_R(750.0);
        t->max_rev_N = HF_R(750.0);
        t->k_thrust_N_s2 = HF_R(1.2);
        t->speed_rate_rps_s = HF_R(50.0);
        t->power_group = (int32_t)i + 1;
    }
    for (uint32_t i = 4; i < 6U; ++i) {
        hf_thruster_cfg_t *t = &v->thr[i];
        t->id = (int32_t)i + 1;
        t->type = HF_THR_VERTICAL;
        t->x_m = i == 4U ? HF_R(0.3) : HF_R(-0.3);
        t->max_fwd_N = HF_R(500.0);
        t->max_rev_N = HF_R(500.0);
        t->k_thrust_N_s2 = HF_R(0.8);
        t->speed_rate_rps_s = HF_R(50.0);
        t->power_group = (int32_t)i + 1;
    }
    v->alloc_method = HF_ALLOC_WALSH;
    v->length_m = HF_R(1.5);
    const hf_real_t mass[HF_DOF] = {HF_R(120.0), HF_R(180.0), HF_R(25.0)};
    const hf_real_t damp[HF_DOF] = {HF_R(60.0), HF_R(150.0), HF_R(20.0)};
    const hf_real_t kp[HF_DOF] = {HF_R(800.0), HF_R(800.0), HF_R(300.0)};
    const hf_real_t kd[HF_DOF] = {HF_R(600.0), HF_R(700.0), HF_R(120.0)};
    const hf_real_t ki[HF_DOF] = {HF_R(40.0), HF_R(40.0), HF_R(15.0)};
    const hf_real_t vmax[HF_DOF] = {HF_R(1.0), HF_R(0.5), deg(HF_R(30.0))};
    const hf_real_t amax[HF_DOF] = {HF_R(0.2), HF_R(0.1), deg(HF_R(20.0))};
    set_axes(v, (const hf_real_t *const[7]){mass, damp, kp, kd, ki, vmax, amax});
    v->gains.ti_s = HF_R(10.0);
    v->depth.enabled = true;
    v->depth.kp_N_m = HF_R(400.0);
    v->depth.kd_N_s_m = HF_R(300.0);
    v->depth.ki_N_m_s = HF_R(20.0);
    v->depth.mass_kg = HF_R(200.0);
    v->depth.damp_N_s_m = HF_R(100.0);
    v->depth.max_speed_m_s = HF_R(0.3);
    v->wave_peak_period_s = HF_R(6.0);
    v->wave_damping = HF_R(0.1);
}

static void tick(hf_controller_t *ctl, hf_real_t x_m)
{
    g_in.z[0] = x_m;
    g_in.z_valid = true;
    g_in.depth_m = HF_R(5.0);
    g_in.depth_valid = true;
    g_in.ready = 0x3FU;
    hf_controller_step(ctl, &g_in, &g_out);
    g_sink += (int32_t)g_out.st.alloc_flags;
}

int main(void)
{
    make_tanker(&g_tanker);
    make_rov(&g_rov);
    g_sink = (int32_t)hf_controller_config_default(&g_cfg, &g_tanker, HF_R(0.5));
    g_sink += (int32_t)hf_controller_init(&g_ctl_tanker, &g_tanker, &g_cfg);
    g_sink += (int32_t)hf_controller_config_default(&g_cfg, &g_rov, HF_R(0.1));
    g_sink += (int32_t)hf_controller_init(&g_ctl_rov, &g_rov, &g_cfg);
    const hf_real_t sp[HF_DOF] = {HF_R(10.0), HF_R(0.0), HF_R(0.0)};
    g_sink += (int32_t)hf_controller_set_point(&g_ctl_tanker, sp);
    g_sink += (int32_t)hf_cfgmat_build(&g_rov_cm, &g_rov);
    g_sink += (int32_t)hf_walsh_init_cfgmat(&g_walsh, &g_rov_cm, &g_rov, NULL);
    static const q31_t tau_q[3] = {0x10000000, 0x08000000, -0x04000000};
    for (uint32_t k = 0;; ++k) {
        tick(&g_ctl_tanker, (hf_real_t)(k & 7U));
        tick(&g_ctl_rov, (hf_real_t)(k & 3U));
        hf_walsh_step_q31(&g_walsh, tau_q, &g_q31_out);
        g_sink += g_q31_out.f[0];
    }
}
