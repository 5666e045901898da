/// @file hf_controller.c
/// The controller tick (see hf_controller.h).
#include "hf_controller.h"
#include "hf_math.h"

/// Relative shortfall of the achieved thrust (of tau_max) that counts as saturation.
#define HF_CTL_SAT_REL HF_R(1e-3)

static hf_thr_mask_t thr_mask(uint32_t n)
{
    return n >= 32U ? (hf_thr_mask_t)0xFFFFFFFFu : (hf_thr_mask_t)(((hf_thr_mask_t)1U << n) - 1U);
}

hf_status_t hf_controller_config_default(hf_controller_config_t *cfg, const hf_vessel_t *vessel,
                                         hf_real_t dt_s)
{
    if (cfg == NULL || vessel == NULL) {
        return HF_E_ARG;
    }
    cfg->dt_s = dt_s;
    cfg->pid_mode = HF_PID_WINDOWED;
    cfg->feedforward = true;
    cfg->bias_feedforward = vessel->bias_feedforward;
    hf_status_t st = hf_ekf_config_default(&cfg->ekf, vessel, dt_s);
    if (st == HF_OK) {
        st = hf_guid_config_default(&cfg->guid, vessel, dt_s);
    }
    hf_alloc_config_default(&cfg->alloc);
    cfg->alloc.method = vessel->alloc_method;
    /* 0.5 s, or 2 ticks if that is longer (the alpha-beta filter needs at least 2 dt). */
    cfg->depth_filter_s = hf_max(HF_R(0.5), HF_R(2.0) * dt_s);
    /* Capacity bound per axis: every column at its thruster's largest rating. */
    hf_cfgmat_t cm;
    for (unsigned j = 0; j < HF_DOF; ++j) {
        cfg->tau_max[j] = HF_R(0.0);
    }
    if (st == HF_OK) {
        st = hf_cfgmat_build(&cm, vessel);
    }
    if (st == HF_OK) {
        for (uint32_t c = 0; c < cm.m; ++c) {
            const hf_thruster_cfg_t *th = &vessel->thr[cm.col_thr[c]];
            const hf_real_t f = hf_max(th->max_fwd_N, th->max_rev_N);
            for (unsigned j = 0; j < HF_DOF; ++j) {
                cfg->tau_max[j] += hf_fabs(cm.t[j][c]) * f;
            }
        }
    }
    return st;
}

static void zero_commands(hf_controller_t *self, hf_controller_output_t *out)
{
    out->thr.n = self->n_thr;
    out->thr.flags = 0;
    for (uint32_t i = 0; i < HF_MAX_THRUSTERS; ++i) {
        out->thr.cmd[i].thrust_N = HF_R(0.0);
        out->thr.cmd[i].speed_rps = HF_R(0.0);
        out->thr.cmd[i].angle_rad = i < self->n_thr ? self->angle_cmd[i] : HF_R(0.0);
        out->thr.cmd[i].flags = 0;
    }
    for (uint32_t c = 0; c < HF_MAX_GEN; ++c) {
        out->f[c] = HF_R(0.0);
    }
}

hf_status_t hf_controller_init(hf_controller_t *self, const hf_vessel_t *vessel,
                               const hf_controller_config_t *cfg)
{
    if (self == NULL) {
        return HF_E_ARG;
    }
    self->configured = false;
    self->n_thr = 0;
    if (vessel == NULL || cfg == NULL || !hf_isfinite(cfg->dt_s) ||
        vessel->n_thrusters > HF_MAX_THRUSTERS) {
        return HF_E_ARG;
    }
    if (!(cfg->dt_s > HF_R(0.0))) {
        return HF_E_RANGE;
    }
    /* The depth filter's time constant matters only with a depth loop (a vessel without one,
     * e.g. the tanker at 2 Hz, may leave any value there). */
    bool has_vert = false;
    for (uint32_t i = 0; i < vessel->n_thrusters; ++i) {
        has_vert = has_vert || vessel->thr[i].type == HF_THR_VERTICAL;
    }
    if (vessel->depth.enabled && has_vert) {
        if (!hf_isfinite(cfg->depth_filter_s)) {
            return HF_E_ARG;
        }
        if (!(cfg->depth_filter_s >= HF_R(2.0) * cfg->dt_s)) {
            return HF_E_RANGE;
        }
    }
    if (!hf_isfinite(vessel->control_point_m[0]) || !hf_isfinite(vessel->control_point_m[1])) {
        return HF_E_ARG;
    }
    self->cfg = *cfg;
    self->cfg.ekf.dt_s = cfg->dt_s;
    self->cfg.guid.dt_s = cfg->dt_s;
    hf_status_t st = hf_ekf_init(&self->ekf, &self->cfg.ekf);
    if (st == HF_OK) {
        st = hf_guid_init(&self->guid, &self->cfg.guid);
    }
    if (st == HF_OK) {
        hf_pid_config_t pc;
        pc.n_axes = HF_DOF;
        pc.mode = cfg->pid_mode;
        pc.dt_s = cfg->dt_s;
        pc.ti_s = vessel->gains.ti_s;
        for (unsigned j = 0; j < HF_DOF; ++j) {
            pc.kp[j] = vessel->gains.kp[j];
            pc.kd[j] = vessel->gains.kd[j];
            pc.ki[j] = vessel->gains.ki[j];
            pc.fi_max[j] = cfg->tau_max[j];
            pc.tau_max[j] = cfg->tau_max[j];
        }
        st = hf_pid_init(&self->pid, &pc);
    }
    /* Vertical thrusters and the depth loop. */
    self->n_vert = 0;
    hf_real_t heave_cap = HF_R(0.0);
    for (uint32_t i = 0; i < vessel->n_thrusters; ++i) {
        const hf_thruster_cfg_t *th = &vessel->thr[i];
        if (th->type == HF_THR_VERTICAL) {
            self->vert_idx[self->n_vert] = (uint8_t)i;
            self->vert_fwd[self->n_vert] = th->max_fwd_N;
            self->vert_rev[self->n_vert] = th->max_rev_N;
            self->vert_k[self->n_vert] = th->k_thrust_N_s2;
            heave_cap += th->max_fwd_N;
            self->n_vert++;
        }
    }
    self->depth_on = vessel->depth.enabled && self->n_vert > 0U;
    if (st == HF_OK && self->depth_on) {
        /* Classic PID with rate gain ki_N_m_s: F_I = (ki / ti) int e dt with ti = 1 s (or
         * dt, if longer, with ki scaled to keep the rate). */
        hf_pid_config_t dc;
        dc.n_axes = 1;
        dc.mode = HF_PID_CLASSIC;
        dc.dt_s = cfg->dt_s;
        dc.ti_s = hf_max(HF_R(1.0), cfg->dt_s);
        dc.kp[0] = vessel->depth.kp_N_m;
        dc.kd[0] = vessel->depth.kd_N_s_m;
        dc.ki[0] = vessel->depth.ki_N_m_s * dc.ti_s;
        dc.fi_max[0] = heave_cap;
        dc.tau_max[0] = heave_cap;
        st = hf_pid_init(&self->depth_pid, &dc);
    }
    if (st == HF_OK) {
        self->cfg.alloc.method = vessel->alloc_method; /* the vessel decides (see the header) */
        st = hf_alloc_init(&self->alloc, vessel, &self->cfg.alloc);
    }
    if (st == HF_OK) {
        st = hf_thrlim_init(&self->lim, vessel, cfg->dt_s);
    }
    if (st != HF_OK) {
        return st;
    }
    self->n_thr = vessel->n_thrusters;
    self->cp[0] = vessel->control_point_m[0];
    self->cp[1] = vessel->control_point_m[1];
    for (unsigned j = 0; j < HF_DOF; ++j) {
        self->mass[j] = vessel->mass_diag[j];
        self->damp[j] = vessel->damp_lin[j];
    }
    /* Alpha-beta filter with a double pole at -1/tau (critically damped); unused without a
     * depth loop. */
    const hf_real_t r = self->depth_on ? cfg->dt_s / cfg->depth_filter_s : HF_R(0.0);
    self->depth_alpha = HF_R(2.0) * r;
    self->depth_beta = r * r;
    self->configured = true;
    hf_controller_reset(self);
    return HF_OK;
}

void hf_controller_reset(hf_controller_t *self)
{
    if (!self->configured) {
        return;
    }
    hf_ekf_reset(&self->ekf);
    hf_pid_reset(&self->pid);
    hf_pid_reset(&self->depth_pid);
    hf_alloc_reset(&self->alloc);
    hf_thrlim_reset(&self->lim);
    const hf_real_t zero[HF_DOF] = {HF_R(0.0), HF_R(0.0), HF_R(0.0)};
    hf_guid_reset(&self->guid, zero, HF_R(0.0));
    self->have_ref = false;
    self->have_last_ready = false;
    self->last_ready = 0;
    self->depth_init = false;
    self->depth_x = HF_R(0.0);
    self->depth_v = HF_R(0.0);
    self->depth_sat_prev = 0;
    for (unsigned j = 0; j < HF_DOF; ++j) {
        self->tau_prev[j] = HF_R(0.0);
        self->sat_prev[j] = 0;
    }
    for (uint32_t i = 0; i < HF_MAX_THRUSTERS; ++i) {
        self->angle_cmd[i] = HF_R(0.0);
    }
    self->pending = HF_CTL_PENDING_NONE;
    self->pending_depth_set = false;
    self->pending_n = 0;
    const hf_controller_counters_t z = {0};
    self->count = z;
}

hf_status_t hf_controller_set_point(hf_controller_t *self, const hf_real_t eta_sp[HF_DOF])
{
    if (self == NULL || eta_sp == NULL || !self->configured) {
        return HF_E_ARG;
    }
    if (!hf_isfinite(eta_sp[0]) || !hf_isfinite(eta_sp[1]) || !hf_isfinite(eta_sp[2])) {
        return HF_E_ARG;
    }
    if (self->have_ref) {
        return hf_guid_set_point(&self->guid, eta_sp);
    }
    self->pending = HF_CTL_PENDING_SET_POINT;
    for (unsigned j = 0; j < HF_DOF; ++j) {
        self->pending_sp[j] = eta_sp[j];
    }
    return HF_OK;
}

hf_status_t hf_controller_set_depth(hf_controller_t *self, hf_real_t z_m)
{
    if (self == NULL || !self->configured || !hf_isfinite(z_m)) {
        return HF_E_ARG;
    }
    if (self->have_ref) {
        return hf_guid_set_depth(&self->guid, z_m);
    }
    self->pending_depth_set = true;
    self->pending_depth = z_m;
    return HF_OK;
}

hf_status_t hf_controller_set_track(hf_controller_t *self, const hf_waypoint_t *wp, uint32_t n)
{
    if (self == NULL || wp == NULL || n == 0U || !self->configured) {
        return HF_E_ARG;
    }
    if (n > HF_GUID_MAX_WP) {
        return HF_E_CAPACITY;
    }
    for (uint32_t i = 0; i < n; ++i) {
        if (!hf_isfinite(wp[i].x_m) || !hf_isfinite(wp[i].y_m) || !hf_isfinite(wp[i].psi_rad) ||
            !hf_isfinite(wp[i].z_m) || !hf_isfinite(wp[i].speed_m_s) ||
            wp[i].speed_m_s < HF_R(0.0)) {
            return HF_E_ARG;
        }
    }
    if (self->have_ref) {
        return hf_guid_set_track(&self->guid, wp, n);
    }
    self->pending = HF_CTL_PENDING_TRACK;
    self->pending_n = n;
    for (uint32_t i = 0; i < n; ++i) {
        self->pending_wp[i] = wp[i];
    }
    return HF_OK;
}

/// The guidance starts from the first estimate; requests made before are applied then.
static void start_reference(hf_controller_t *self, const hf_real_t eta_cp[HF_DOF])
{
    hf_guid_reset(&self->guid, eta_cp, self->depth_init ? self->depth_x : HF_R(0.0));
    if (self->pending_depth_set) {
        (void)hf_guid_set_depth(&self->guid, self->pending_depth);
    }
    if (self->pending == HF_CTL_PENDING_SET_POINT) {
        (void)hf_guid_set_point(&self->guid, self->pending_sp);
    } else if (self->pending == HF_CTL_PENDING_TRACK) {
        (void)hf_guid_set_track(&self->guid, self->pending_wp, self->pending_n);
    }
    self->pending = HF_CTL_PENDING_NONE;
    self->pending_depth_set = false;
    self->have_ref = true;
}

static int8_t shortfall_dir(hf_real_t demand, hf_real_t achieved, hf_real_t scale)
{
    const hf_real_t d = demand - achieved;
    if (d > HF_CTL_SAT_REL * scale) {
        return 1;
    }
    if (d < -HF_CTL_SAT_REL * scale) {
        return -1;
    }
    return 0;
}

hf_status_t hf_controller_set_fixed_angle(hf_controller_t *self, uint32_t idx, hf_real_t angle_rad)
{
    if (self == NULL || !self->configured) {
        return HF_E_ARG;
    }
    const hf_status_t st = hf_alloc_set_fixed_angle(&self->alloc, idx, angle_rad);
    if (st == HF_OK) {
        hf_thrlim_set_fixed(&self->lim, hf_alloc_fixed_mask(&self->alloc));
    }
    return st;
}

hf_status_t hf_controller_release_angle(hf_controller_t *self, uint32_t idx)
{
    if (self == NULL || !self->configured) {
        return HF_E_ARG;
    }
    const hf_status_t st = hf_alloc_release_angle(&self->alloc, idx);
    hf_thrlim_set_fixed(&self->lim, hf_alloc_fixed_mask(&self->alloc));
    return st;
}

/// Allocation of the horizontal demand over the ready thrusters and the thruster mapping
/// (hf_alloc.h); then the controller's own shortfall test for the PID (sat_dir), which is not
/// an allocator flag.
static void allocate(hf_controller_t *self, const hf_real_t tau[HF_DOF], hf_thr_mask_t ready,
                     const hf_real_t *angle_now, hf_controller_output_t *out)
{
    hf_controller_status_t *st = &out->st;
    const hf_alloc_input_t ai = {{tau[0], tau[1], tau[2]}, ready, angle_now};
    const hf_alloc_output_t *ao = &self->alloc_out;
    hf_alloc_step(&self->alloc, &ai, &self->alloc_out);
    for (uint32_t c = 0; c < HF_MAX_GEN; ++c) {
        out->f[c] = ao->f[c];
    }
    out->thr = ao->thr;
    for (unsigned j = 0; j < HF_DOF; ++j) {
        st->tau_achieved[j] = ao->tau_achieved[j];
    }
    st->alloc_flags = ao->flags;
    if ((ao->flags & HF_ALLOC_FLAG_INFEASIBLE) != 0U) {
        self->count.alloc_infeasible++;
    }
    if ((ao->flags & HF_ALLOC_FLAG_UNDERACTUATED) != 0U) {
        self->count.alloc_underactuated++;
    }
    if ((ao->flags & HF_ALLOC_FLAG_BAD_INPUT) != 0U) {
        self->count.alloc_bad_input++;
    }
}

/// Rate limits on every command (hf_thrlim_step), then tau_achieved, f and the heave achieved
/// of the limited commands (only when a limit held one back: otherwise they are already the
/// commands'), and the shortfall test for the PID on them (sat_dir).
static void rate_limit(hf_controller_t *self, const hf_real_t tau[HF_DOF], hf_thr_mask_t ready,
                       hf_controller_output_t *out)
{
    hf_controller_status_t *st = &out->st;
    hf_thrlim_step(&self->lim, ready, &out->thr);
    if ((out->thr.flags & HF_TM_FLAG_RATE_LIM) != 0U) {
        self->count.thr_rate_limited++;
        hf_thrmap_generalised(&self->alloc.map, &out->thr, out->f, st->tau_achieved);
        if (self->depth_on && self->depth_init) {
            hf_real_t achieved = HF_R(0.0);
            hf_real_t cap = HF_R(0.0);
            for (uint32_t v = 0; v < self->n_vert; ++v) {
                achieved += out->thr.cmd[self->vert_idx[v]].thrust_N;
                cap += self->vert_fwd[v];
            }
            st->heave_achieved_N = achieved;
            self->depth_sat_prev = shortfall_dir(st->heave_demand_N, achieved, cap);
        }
    }
    bool short_any = false;
    for (unsigned j = 0; j < HF_DOF; ++j) {
        st->sat_dir[j] = shortfall_dir(tau[j], st->tau_achieved[j], self->cfg.tau_max[j]);
        short_any = short_any || st->sat_dir[j] != 0;
    }
    if (short_any) {
        self->count.alloc_saturated++;
    }
}

/// Depth filter: alpha-beta on the measured depth (predict only when it is missing).
/// Largest |depth| a measurement may give, m: deeper than any ocean (about 11 km); beyond it
/// the sample is a fault and is taken as missing, so the alpha-beta filter (a stable linear
/// filter) sees bounded inputs and keeps a bounded state.
#define HF_DEPTH_MEAS_MAX_M HF_R(12000.0)

static void depth_filter(hf_controller_t *self, const hf_controller_input_t *in)
{
    const hf_real_t dt = self->cfg.dt_s;
    const bool valid =
        in->depth_valid && hf_isfinite(in->depth_m) && hf_fabs(in->depth_m) <= HF_DEPTH_MEAS_MAX_M;
    if (!valid) {
        self->count.depth_missing++;
    }
    if (!self->depth_init) {
        if (valid) {
            self->depth_x = in->depth_m;
            self->depth_v = HF_R(0.0);
            self->depth_init = true;
        }
        return;
    }
    self->depth_x += self->depth_v * dt;
    if (valid) {
        const hf_real_t r = in->depth_m - self->depth_x;
        self->depth_x += self->depth_alpha * r;
        self->depth_v += self->depth_beta / dt * r;
    }
}

/// Depth control: classic PID to the reference, equal share over the ready vertical thrusters.
static void depth_control(hf_controller_t *self, hf_thr_mask_t ready, hf_controller_output_t *out)
{
    hf_controller_status_t *st = &out->st;
    if (!self->depth_init) {
        return;
    }
    st->depth_est_m = self->depth_x;
    st->depth_rate_m_s = self->depth_v;
    hf_pid_input_t pi;
    hf_pid_output_t po;
    for (unsigned a = 0; a < HF_PID_MAX_AXES; ++a) {
        pi.e[a] = HF_R(0.0);
        pi.e_dot[a] = HF_R(0.0);
        pi.sat_dir[a] = 0;
    }
    pi.e[0] = st->ref.z_d - self->depth_x;
    pi.e_dot[0] = st->ref.z_d_dot - self->depth_v;
    pi.sat_dir[0] = self->depth_sat_prev;
    hf_pid_step(&self->depth_pid, &pi, &po);
    const hf_real_t demand = po.tau[0];
    uint32_t n_ready = 0;
    for (uint32_t v = 0; v < self->n_vert; ++v) {
        n_ready += (ready >> self->vert_idx[v]) & 1U;
    }
    hf_real_t achieved = HF_R(0.0);
    hf_real_t cap = HF_R(0.0);
    for (uint32_t v = 0; v < self->n_vert; ++v) {
        hf_thr_cmd_t *cmd = &out->thr.cmd[self->vert_idx[v]];
        const bool ok = ((ready >> self->vert_idx[v]) & 1U) != 0U;
        const hf_real_t want = ok ? demand / (hf_real_t)n_ready : HF_R(0.0);
        const hf_real_t f = hf_clamp(want, -self->vert_rev[v], self->vert_fwd[v]);
        cmd->thrust_N = f;
        cmd->angle_rad = HF_R(0.0);
        cmd->speed_rps = hf_thrmap_speed_rps(f, self->vert_k[v]);
        cmd->flags = f != want ? HF_TM_FLAG_CLAMPED : 0U;
        out->thr.flags |= cmd->flags;
        achieved += f;
        cap += self->vert_fwd[v];
    }
    st->heave_demand_N = demand;
    st->heave_achieved_N = achieved;
    st->depth_f_i = po.f_i[0];
    self->depth_sat_prev = shortfall_dir(demand, achieved, cap);
}

void hf_controller_step(hf_controller_t *self, const hf_controller_input_t *in,
                        hf_controller_output_t *out)
{
    /* A zero status from static storage, not a stack temporary. */
    static const hf_controller_status_t k_zero_status;
    hf_controller_status_t *st = &out->st;
    *st = k_zero_status;
    if (!self->configured) {
        zero_commands(self, out);
        return;
    }
    self->count.ticks++;

    /* Readiness: a changed set takes effect in this tick (inside hf_alloc_step). */
    const hf_thr_mask_t ready = in->ready & thr_mask(self->n_thr);
    if (!self->have_last_ready || ready != self->last_ready) {
        if (self->have_last_ready) {
            self->count.ready_changes++;
        }
        self->last_ready = ready;
        self->have_last_ready = true;
    }

    /* 1. Estimator, predicted with the thrust achieved since the last tick. */
    hf_ekf_input_t ei;
    for (unsigned j = 0; j < HF_DOF; ++j) {
        ei.z[j] = in->z[j];
        ei.tau_prev[j] = self->tau_prev[j];
    }
    ei.z_valid = in->z_valid;
    hf_ekf_step(&self->ekf, &ei, &st->est);
    if (in->heading_valid || in->vel_valid || in->yaw_rate_valid) {
        const hf_ekf_aux_t aux = {
            in->heading_rad, in->heading_valid,  {in->vel_body_m_s[0], in->vel_body_m_s[1]},
            in->vel_valid,   in->yaw_rate_rad_s, in->yaw_rate_valid};
        hf_ekf_update_aux(&self->ekf, &aux, &st->est);
    }
    switch (st->est.meas) {
    case HF_EKF_MEAS_MISSING:
        self->count.meas_missing++;
        break;
    case HF_EKF_MEAS_NAN:
        self->count.meas_nan++;
        break;
    case HF_EKF_MEAS_GATED:
        self->count.meas_gated++;
        break;
    case HF_EKF_MEAS_REINIT:
        self->count.ekf_reinit++;
        break;
    case HF_EKF_MEAS_FUSED:
    case HF_EKF_MEAS_INIT:
        break;
    }
    st->walsh = self->alloc.method == HF_ALLOC_WALSH;
    if (!st->est.initialised) {
        /* Zero demand, still through the rate limits (a drive running down from a previous
         * command ramps; before the first estimate every command is zero anyway). */
        zero_commands(self, out);
        hf_thrlim_step(&self->lim, ready, &out->thr);
        hf_thrmap_generalised(&self->alloc.map, &out->thr, out->f, self->tau_prev);
        for (uint32_t i = 0; i < self->n_thr; ++i) {
            self->angle_cmd[i] = out->thr.cmd[i].angle_rad;
        }
        st->count = self->count;
        return;
    }

    /* 2. Guidance on the controlled point. */
    const hf_real_t *eta = st->est.eta;
    const hf_real_t cs = hf_cos(eta[2]), sn = hf_sin(eta[2]);
    st->eta_cp[0] = eta[0] + cs * self->cp[0] - sn * self->cp[1];
    st->eta_cp[1] = eta[1] + sn * self->cp[0] + cs * self->cp[1];
    st->eta_cp[2] = eta[2];
    if (self->depth_on) {
        depth_filter(self, in);
    }
    if (!self->have_ref) {
        start_reference(self, st->eta_cp);
    }
    const hf_guid_input_t gi = {{st->eta_cp[0], st->eta_cp[1], st->eta_cp[2]}, self->depth_x};
    hf_guid_step(&self->guid, &gi, &st->ref);

    /* 3. PD + windowed I (eq. 14-16) at the control point, in the body frame. */
    hf_pid_input_t pi = {0}; /* every field is written below; zeroed for the static analysers */
    hf_pid_output_t po;
    hf_pid_cp_input_t ci;
    for (unsigned j = 0; j < HF_DOF; ++j) {
        ci.eta_d[j] = st->ref.eta_d[j];
        ci.eta_d_dot[j] = st->ref.eta_d_dot[j];
        ci.eta[j] = eta[j];
        ci.nu[j] = st->est.nu[j];
    }
    ci.cp_m[0] = self->cp[0];
    ci.cp_m[1] = self->cp[1];
    hf_pid_cp_error(&ci, &pi);
    for (unsigned j = 0; j < HF_DOF; ++j) {
        pi.sat_dir[j] = self->sat_prev[j];
        st->e_body[j] = pi.e[j];
    }
    hf_pid_step(&self->pid, &pi, &po);
    hf_real_t tau[HF_DOF] = {po.tau[0], po.tau[1], po.tau[2]};
    if (self->cfg.feedforward) {
        const hf_real_t *a = st->ref.eta_d_ddot, *v = st->ref.eta_d_dot;
        tau[0] += self->mass[0] * (cs * a[0] + sn * a[1]) + self->damp[0] * (cs * v[0] + sn * v[1]);
        tau[1] +=
            self->mass[1] * (-sn * a[0] + cs * a[1]) + self->damp[1] * (-sn * v[0] + cs * v[1]);
        tau[2] += self->mass[2] * a[2] + self->damp[2] * v[2];
    }
    if (self->cfg.bias_feedforward) {
        const hf_real_t *b = st->est.bias;
        tau[0] -= cs * b[0] + sn * b[1];
        tau[1] -= -sn * b[0] + cs * b[1];
        tau[2] -= b[2];
    }
    for (unsigned j = 0; j < HF_DOF; ++j) {
        tau[j] = hf_clamp(tau[j], -self->cfg.tau_max[j], self->cfg.tau_max[j]);
        st->tau_demand[j] = tau[j];
        st->f_i[j] = po.f_i[j];
    }
    st->window_edge = po.window_edge;
    self->count.pid_bad_input = self->pid.n_bad_input;

    /* 4. Allocation over the ready thrusters, 5. mapping (both in hf_alloc_step; a thruster
     * not ready has zero thrust and speed). Every command of out is written here. */
    allocate(self, tau, ready, in->angles_valid ? in->angle_rad : self->angle_cmd, out);
    if ((out->thr.flags & HF_TM_FLAG_CLAMPED) != 0U) {
        self->count.thr_clamped++;
    }

    /* 6. Depth. */
    if (self->depth_on) {
        depth_control(self, ready, out);
    }

    /* 7. Rate limits; what is achieved is what the limited commands give. */
    rate_limit(self, tau, ready, out);
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        self->angle_cmd[i] = out->thr.cmd[i].angle_rad;
    }

    for (unsigned j = 0; j < HF_DOF; ++j) {
        self->tau_prev[j] = st->tau_achieved[j];
        self->sat_prev[j] = st->sat_dir[j];
    }
    st->ready = true;
    st->count = self->count;
}
