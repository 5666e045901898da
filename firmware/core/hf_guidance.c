/// @file hf_guidance.c
/// DP reference model and ROV waypoint track (see hf_guidance.h).
#include "hf_guidance.h"
#include "hf_math.h"

static hf_real_t bounded_omega(hf_real_t kp, hf_real_t m, hf_real_t a_max, hf_real_t v_max)
{
    /* Braking from v_max with the linear law needs v w / (4 zeta) <= a_max; with zeta = 1 take
     * half of that bound, and stay below the closed loop's bandwidth sqrt(kp / m). */
    hf_real_t w = HF_R(2.0) * a_max / v_max;
    if (kp > HF_R(0.0) && m > HF_R(0.0)) {
        w = hf_min(w, hf_sqrt(kp / m));
    }
    return w;
}

hf_status_t hf_guid_config_default(hf_guid_config_t *cfg, const hf_vessel_t *vessel, hf_real_t dt_s)
{
    if (cfg == NULL || vessel == NULL) {
        return HF_E_ARG;
    }
    cfg->dt_s = dt_s;
    for (unsigned j = 0; j < HF_DOF; ++j) {
        cfg->v_max[j] = vessel->max_speed[j];
        cfg->a_max[j] = vessel->max_accel[j];
        cfg->zeta[j] = HF_R(1.0);
        cfg->omega[j] = cfg->v_max[j] > HF_R(0.0)
                            ? bounded_omega(vessel->gains.kp[j], vessel->mass_diag[j],
                                            cfg->a_max[j], cfg->v_max[j])
                            : HF_R(0.0);
        cfg->jerk_max[j] = HF_R(4.0) * cfg->omega[j] * cfg->a_max[j];
    }
    cfg->depth_v_max =
        vessel->depth.max_speed_m_s > HF_R(0.0) ? vessel->depth.max_speed_m_s : HF_R(0.3);
    cfg->depth_a_max = HF_R(0.1);
    cfg->depth_omega = bounded_omega(vessel->depth.kp_N_m, vessel->depth.mass_kg, cfg->depth_a_max,
                                     cfg->depth_v_max);
    cfg->accept_radius_m = hf_max(HF_R(0.5), HF_R(0.01) * vessel->length_m);
    cfg->accept_heading_rad = HF_R(5.0) * HF_PI / HF_R(180.0);
    return HF_OK;
}

static bool pos(hf_real_t a)
{
    return hf_isfinite(a) && a > HF_R(0.0);
}

hf_status_t hf_guid_init(hf_guid_t *self, const hf_guid_config_t *cfg)
{
    if (self == NULL) {
        return HF_E_ARG;
    }
    self->configured = false;
    if (cfg == NULL) {
        return HF_E_ARG;
    }
    const hf_real_t scal[] = {cfg->dt_s,        cfg->depth_v_max,     cfg->depth_a_max,
                              cfg->depth_omega, cfg->accept_radius_m, cfg->accept_heading_rad};
    for (unsigned k = 0; k < sizeof scal / sizeof scal[0]; ++k) {
        if (!hf_isfinite(scal[k])) {
            return HF_E_ARG;
        }
        if (!pos(scal[k])) {
            return HF_E_RANGE;
        }
    }
    for (unsigned j = 0; j < HF_DOF; ++j) {
        const hf_real_t v[] = {cfg->v_max[j], cfg->a_max[j], cfg->omega[j], cfg->zeta[j]};
        for (unsigned k = 0; k < 4U; ++k) {
            if (!hf_isfinite(v[k])) {
                return HF_E_ARG;
            }
            if (!pos(v[k])) {
                return HF_E_RANGE;
            }
        }
        if (!hf_isfinite(cfg->jerk_max[j])) {
            return HF_E_ARG;
        }
        if (cfg->jerk_max[j] < HF_R(0.0)) {
            return HF_E_RANGE;
        }
    }
    self->cfg = *cfg;
    self->configured = true;
    const hf_real_t zero[HF_DOF] = {HF_R(0.0), HF_R(0.0), HF_R(0.0)};
    hf_guid_reset(self, zero, HF_R(0.0));
    return HF_OK;
}

void hf_guid_reset(hf_guid_t *self, const hf_real_t eta0[HF_DOF], hf_real_t z0_m)
{
    for (unsigned j = 0; j < HF_DOF; ++j) {
        const hf_real_t e = hf_isfinite(eta0[j]) ? eta0[j] : HF_R(0.0);
        self->eta_r[j] = j == 2U ? hf_wrap_pi(e) : e;
        self->target[j] = self->eta_r[j];
        self->v_r[j] = HF_R(0.0);
        self->a_r[j] = HF_R(0.0);
    }
    self->z_r = hf_isfinite(z0_m) ? z0_m : HF_R(0.0);
    self->zv_r = HF_R(0.0);
    self->z_target = self->z_r;
    self->mode = HF_GUID_DP;
    self->phase = HF_GUID_HOLD;
    self->n_wp = 0;
    self->leg = 0;
    self->s = self->s_dot = self->leg_len = HF_R(0.0);
    self->track_done = false;
    self->n_bad_input = 0;
}

hf_status_t hf_guid_set_point(hf_guid_t *self, const hf_real_t eta_sp[HF_DOF])
{
    if (self == NULL || eta_sp == NULL) {
        return HF_E_ARG;
    }
    if (!hf_isfinite(eta_sp[0]) || !hf_isfinite(eta_sp[1]) || !hf_isfinite(eta_sp[2])) {
        self->n_bad_input++;
        return HF_E_ARG;
    }
    self->target[0] = eta_sp[0];
    self->target[1] = eta_sp[1];
    self->target[2] = hf_wrap_pi(eta_sp[2]);
    self->mode = HF_GUID_DP;
    self->phase = HF_GUID_HOLD;
    self->track_done = false;
    return HF_OK;
}

hf_status_t hf_guid_set_depth(hf_guid_t *self, hf_real_t z_m)
{
    if (self == NULL) {
        return HF_E_ARG;
    }
    if (!hf_isfinite(z_m)) {
        self->n_bad_input++;
        return HF_E_ARG;
    }
    self->z_target = z_m;
    return HF_OK;
}

/// Largest speed along the unit direction (dx, dy) in earth frame that keeps the body-frame
/// components (heading psi) within lim[0] (surge) and lim[1] (sway).
static hf_real_t along_limit(hf_real_t dx, hf_real_t dy, hf_real_t psi, const hf_real_t lim[2])
{
    const hf_real_t c = hf_cos(psi), s = hf_sin(psi);
    const hf_real_t bu = hf_fabs(c * dx + s * dy);
    const hf_real_t bv = hf_fabs(-s * dx + c * dy);
    hf_real_t u = HF_R(1e30);
    if (bu > HF_R(1e-6)) {
        u = hf_min(u, lim[0] / bu);
    }
    if (bv > HF_R(1e-6)) {
        u = hf_min(u, lim[1] / bv);
    }
    return u;
}

/// At the start of leg `self->leg`: hold the position, turn to the leg's heading.
static void begin_turn(hf_guid_t *self)
{
    const hf_waypoint_t *w = &self->wp[self->leg];
    self->target[0] = self->eta_r[0];
    self->target[1] = self->eta_r[1];
    self->target[2] = w->psi_rad;
    self->z_target = w->z_m;
    self->phase = HF_GUID_TURN;
}

static void start_leg(hf_guid_t *self)
{
    const hf_waypoint_t *w = &self->wp[self->leg];
    self->leg_start[0] = self->eta_r[0];
    self->leg_start[1] = self->eta_r[1];
    const hf_real_t dx = w->x_m - self->eta_r[0];
    const hf_real_t dy = w->y_m - self->eta_r[1];
    self->leg_len = hf_sqrt(dx * dx + dy * dy);
    if (self->leg_len > HF_R(1e-6)) {
        self->leg_dir[0] = dx / self->leg_len;
        self->leg_dir[1] = dy / self->leg_len;
    } else {
        self->leg_dir[0] = HF_R(1.0);
        self->leg_dir[1] = HF_R(0.0);
        self->leg_len = HF_R(0.0);
    }
    self->leg_speed =
        along_limit(self->leg_dir[0], self->leg_dir[1], self->eta_r[2], self->cfg.v_max);
    if (w->speed_m_s > HF_R(0.0)) {
        self->leg_speed = hf_min(self->leg_speed, w->speed_m_s); /* the mission's speed */
    }
    self->leg_accel =
        along_limit(self->leg_dir[0], self->leg_dir[1], self->eta_r[2], self->cfg.a_max);
    self->s = HF_R(0.0);
    self->s_dot = HF_R(0.0);
    /* The heading is held on the leg. The leg starts from rest: the turn's residual rates
     * (below its 1e-3 settling bound) are dropped. */
    self->target[2] = self->eta_r[2];
    for (unsigned j = 0; j < HF_DOF; ++j) {
        self->v_r[j] = HF_R(0.0);
        self->a_r[j] = HF_R(0.0);
    }
    self->phase = HF_GUID_TRANSIT;
}

hf_status_t hf_guid_set_track(hf_guid_t *self, const hf_waypoint_t *wp, uint32_t n)
{
    if (self == NULL || wp == NULL || n == 0U) {
        return HF_E_ARG;
    }
    if (n > HF_GUID_MAX_WP) {
        return HF_E_CAPACITY;
    }
    /* `loop unroll` (here and below) is for Frama-C EVA (docs/eva.md): each waypoint is then
     * checked and copied on its own, not as a merge of all of them. */
    /*@ loop unroll HF_GUID_MAX_WP; */
    for (uint32_t i = 0; i < n; ++i) {
        if (!hf_isfinite(wp[i].x_m) || !hf_isfinite(wp[i].y_m) || !hf_isfinite(wp[i].psi_rad) ||
            !hf_isfinite(wp[i].z_m) || !hf_isfinite(wp[i].speed_m_s) ||
            wp[i].speed_m_s < HF_R(0.0)) {
            self->n_bad_input++;
            return HF_E_ARG;
        }
    }
    /*@ loop unroll HF_GUID_MAX_WP; */
    for (uint32_t i = 0; i < n; ++i) {
        self->wp[i] = wp[i];
        self->wp[i].psi_rad = hf_wrap_pi(wp[i].psi_rad);
    }
    self->n_wp = n;
    self->leg = 0;
    self->mode = HF_GUID_TRACK;
    self->track_done = false;
    begin_turn(self);
    return HF_OK;
}

/// Rotate the earth-frame (x, y) of vec into the body frame of psi, clamp each component to
/// lim[0], lim[1], rotate back. A NaN component becomes the lower bound (hf_clamp).
static void clamp_body(hf_real_t vec[HF_DOF], hf_real_t c, hf_real_t s, const hf_real_t lim[])
{
    const hf_real_t bu = hf_clamp(c * vec[0] + s * vec[1], -lim[0], lim[0]);
    const hf_real_t bv = hf_clamp(-s * vec[0] + c * vec[1], -lim[1], lim[1]);
    vec[0] = c * bu - s * bv;
    vec[1] = s * bu + c * bv;
    vec[2] = hf_clamp(vec[2], -lim[2], lim[2]);
}

/// Rate-limited 2nd-order reference model towards self->target (all three axes).
static void refmodel_step(hf_guid_t *self)
{
    const hf_guid_config_t *c = &self->cfg;
    const hf_real_t dt = c->dt_s;
    const hf_real_t cs = hf_cos(self->eta_r[2]), sn = hf_sin(self->eta_r[2]);
    hf_real_t a[HF_DOF];
    for (unsigned j = 0; j < HF_DOF; ++j) {
        hf_real_t e = self->target[j] - self->eta_r[j];
        if (j == 2U) {
            e = hf_wrap_pi(e);
        }
        a[j] = c->omega[j] * c->omega[j] * e - HF_R(2.0) * c->zeta[j] * c->omega[j] * self->v_r[j];
    }
    clamp_body(a, cs, sn, c->a_max);
    /* Jerk limit: the acceleration ramps (no step of the feed-forward M a_d at a jump). */
    for (unsigned j = 0; j < HF_DOF; ++j) {
        if (c->jerk_max[j] > HF_R(0.0)) {
            const hf_real_t da = c->jerk_max[j] * dt;
            a[j] = hf_clamp(a[j], self->a_r[j] - da, self->a_r[j] + da);
        }
    }
    for (unsigned j = 0; j < HF_DOF; ++j) {
        self->v_r[j] += a[j] * dt;
    }
    clamp_body(self->v_r, cs, sn, c->v_max);
    for (unsigned j = 0; j < HF_DOF; ++j) {
        self->eta_r[j] += self->v_r[j] * dt;
        self->a_r[j] = a[j];
    }
    self->eta_r[2] = hf_wrap_pi(self->eta_r[2]);
}

/// Trapezoidal along-track profile on the current leg; returns true on arrival.
static bool transit_step(hf_guid_t *self)
{
    const hf_real_t dt = self->cfg.dt_s;
    const hf_real_t rem = self->leg_len - self->s;
    /* Speed allowed so as to stop at the waypoint with leg_accel. */
    const hf_real_t v_brake = hf_sqrt(HF_R(2.0) * self->leg_accel * hf_max(rem, HF_R(0.0)));
    const hf_real_t v_goal = hf_min(self->leg_speed, v_brake);
    const hf_real_t acc = hf_clamp((v_goal - self->s_dot) / dt, -self->leg_accel, self->leg_accel);
    self->s_dot = hf_max(self->s_dot + acc * dt, HF_R(0.0));
    self->s += self->s_dot * dt;
    bool arrived = false;
    if (self->s >= self->leg_len || (rem < HF_R(1e-3) && self->s_dot < HF_R(1e-3))) {
        self->s = self->leg_len;
        self->s_dot = HF_R(0.0);
        arrived = true;
    }
    self->eta_r[0] = self->leg_start[0] + self->s * self->leg_dir[0];
    self->eta_r[1] = self->leg_start[1] + self->s * self->leg_dir[1];
    self->v_r[0] = self->s_dot * self->leg_dir[0];
    self->v_r[1] = self->s_dot * self->leg_dir[1];
    self->a_r[0] = arrived ? HF_R(0.0) : acc * self->leg_dir[0];
    self->a_r[1] = arrived ? HF_R(0.0) : acc * self->leg_dir[1];
    self->v_r[2] = HF_R(0.0);
    self->a_r[2] = HF_R(0.0);
    return arrived;
}

static void depth_step(hf_guid_t *self)
{
    const hf_guid_config_t *c = &self->cfg;
    const hf_real_t w = c->depth_omega;
    const hf_real_t a = hf_clamp(w * w * (self->z_target - self->z_r) - HF_R(2.0) * w * self->zv_r,
                                 -c->depth_a_max, c->depth_a_max);
    self->zv_r = hf_clamp(self->zv_r + a * c->dt_s, -c->depth_v_max, c->depth_v_max);
    self->z_r += self->zv_r * c->dt_s;
}

void hf_guid_step(hf_guid_t *self, const hf_guid_input_t *in, hf_guid_output_t *out)
{
    if (self->configured) {
        if (self->mode == HF_GUID_TRACK && !self->track_done) {
            const hf_waypoint_t *w = &self->wp[self->leg];
            if (self->phase == HF_GUID_TRANSIT) {
                if (transit_step(self)) {
                    if (self->leg + 1U < self->n_wp) {
                        self->leg++;
                        begin_turn(self);
                    } else {
                        self->target[0] = w->x_m;
                        self->target[1] = w->y_m;
                        self->target[2] = self->eta_r[2];
                        self->track_done = true;
                        self->phase = HF_GUID_HOLD;
                    }
                }
            } else {
                refmodel_step(self);
                const hf_real_t dx = in->eta[0] - self->eta_r[0];
                const hf_real_t dy = in->eta[1] - self->eta_r[1];
                const bool ref_there =
                    hf_fabs(hf_wrap_pi(self->eta_r[2] - w->psi_rad)) < HF_R(1e-3) &&
                    hf_fabs(self->v_r[2]) < HF_R(1e-3);
                const bool vessel_there =
                    dx * dx + dy * dy < self->cfg.accept_radius_m * self->cfg.accept_radius_m &&
                    hf_fabs(hf_wrap_pi(in->eta[2] - w->psi_rad)) < self->cfg.accept_heading_rad;
                if (ref_there && vessel_there) {
                    start_leg(self);
                }
            }
        } else {
            refmodel_step(self);
        }
        depth_step(self);
    }
    for (unsigned j = 0; j < HF_DOF; ++j) {
        out->eta_d[j] = self->eta_r[j];
        out->eta_d_dot[j] = self->v_r[j];
        out->eta_d_ddot[j] = self->a_r[j];
    }
    out->z_d = self->z_r;
    out->z_d_dot = self->zv_r;
    out->mode = self->mode;
    out->phase = self->phase;
    out->leg = self->leg;
    out->track_done = self->track_done;
}
