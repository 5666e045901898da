/// @file hf_thrfault.c
/// Thruster fault detection from the drives' feedback (see hf_thrfault.h).
#include "hf_thrfault.h"
#include "hf_math.h"

hf_status_t hf_thrfault_config_default(hf_thrfault_config_t *cfg)
{
    if (cfg == NULL) {
        return HF_E_ARG;
    }
    cfg->persist_s = HF_R(2.0);
    cfg->active_frac = HF_R(0.10);
    cfg->follow_frac = HF_R(0.5);
    cfg->follow_min_frac = HF_R(0.05);
    cfg->angle_tol_rad = HF_R(5.0) * HF_PI / HF_R(180.0);
    cfg->frozen_move_frac = HF_R(0.01);
    return HF_OK;
}

static bool positive(hf_real_t v)
{
    return hf_isfinite(v) && v > HF_R(0.0);
}

hf_status_t hf_thrfault_init(hf_thrfault_t *self, const hf_vessel_t *v,
                             const hf_thrfault_config_t *cfg, hf_real_t dt_s)
{
    if (self == NULL || v == NULL || cfg == NULL) {
        return HF_E_ARG;
    }
    self->configured = false;
    if (!positive(dt_s) || !positive(cfg->persist_s) || !positive(cfg->active_frac) ||
        !positive(cfg->follow_frac) || !positive(cfg->follow_min_frac) ||
        !positive(cfg->angle_tol_rad) || !positive(cfg->frozen_move_frac)) {
        return HF_E_ARG;
    }
    if (v->n_thrusters > HF_MAX_THRUSTERS) {
        return HF_E_RANGE;
    }
    self->cfg = *cfg;
    self->n_thr = v->n_thrusters;
    self->dt_s = dt_s;
    for (uint32_t i = 0; i < HF_MAX_THRUSTERS; ++i) {
        self->k_N_s2[i] = HF_R(1.0);
        self->dn_rps[i] = HF_R(1e9);
        self->fwd_N[i] = self->rev_N[i] = HF_R(1.0);
        self->rating_N[i] = HF_R(1.0);
        self->rpm_max[i] = HF_R(1.0);
        self->lag[i] = HF_R(1.0);
        self->settle_s[i] = HF_R(0.0);
        self->slew_rad[i] = HF_R(0.0);
        self->turns[i] = false;
    }
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        const hf_thruster_cfg_t *t = &v->thr[i];
        const hf_real_t r = hf_max(t->max_fwd_N, t->max_rev_N);
        if (!positive(r) || !positive(t->k_thrust_N_s2)) {
            return HF_E_RANGE;
        }
        self->rating_N[i] = r;
        self->rpm_max[i] = HF_R(60.0) * hf_sqrt(r / t->k_thrust_N_s2);
        self->k_N_s2[i] = t->k_thrust_N_s2;
        self->fwd_N[i] = t->max_fwd_N;
        self->rev_N[i] = t->max_rev_N;
        /* no acceleration limit in the file: the shaft follows at once */
        self->dn_rps[i] = positive(t->speed_rate_rps_s) ? t->speed_rate_rps_s * dt_s : HF_R(1e9);
        const hf_real_t tc = hf_isfinite(t->time_const_s) ? t->time_const_s : HF_R(0.0);
        self->lag[i] = tc > HF_R(0.0) ? HF_R(1.0) - hf_exp(-dt_s / tc) : HF_R(1.0);
        self->settle_s[i] = tc > HF_R(0.0) ? tc : HF_R(0.0);
        self->turns[i] = t->type == HF_THR_AZIMUTH || t->type == HF_THR_MAIN_RUDDER;
        self->slew_rad[i] = (self->turns[i] && positive(t->angle_rate_rad_s))
                                ? t->angle_rate_rad_s * dt_s
                                : HF_R(0.0);
    }
    self->configured = true;
    hf_thrfault_reset(self);
    return HF_OK;
}

static void clear_tracking(hf_thrfault_t *self, uint32_t i)
{
    self->expected_N[i] = HF_R(0.0);
    self->n_exp_rps[i] = HF_R(0.0);
    self->angle_exp_rad[i] = HF_R(0.0);
    self->seeded[i] = false;
    self->t_stop[i] = HF_R(0.0);
    self->t_follow[i] = HF_R(0.0);
    self->t_angle[i] = HF_R(0.0);
    self->t_frozen[i] = HF_R(0.0);
    self->last_fb[i][0] = HF_R(0.0);
    self->last_fb[i][1] = HF_R(0.0);
    self->last_fb[i][2] = HF_R(0.0);
    self->cmd_at_change_N[i] = HF_R(0.0);
    self->angle_at_change_rad[i] = HF_R(0.0);
    self->fault[i] = 0U;
    self->detect_s[i] = HF_R(0.0);
}

static hf_thr_mask_t all_mask(uint32_t n)
{
    return n >= 32U ? 0xffffffffU : (((hf_thr_mask_t)1U << n) - 1U);
}

void hf_thrfault_reset(hf_thrfault_t *self)
{
    for (uint32_t i = 0; i < HF_MAX_THRUSTERS; ++i) {
        clear_tracking(self, i);
    }
    self->have_fb = false;
    self->since_fb_s = HF_R(0.0);
    self->n_detected = 0U;
    self->ok = all_mask(self->n_thr);
    self->stuck_only = 0U;
}

void hf_thrfault_clear(hf_thrfault_t *self, uint32_t i)
{
    if (self == NULL || i >= self->n_thr) {
        return;
    }
    clear_tracking(self, i);
    self->ok |= (hf_thr_mask_t)1U << i;
    self->stuck_only &= ~((hf_thr_mask_t)1U << i);
}

/// Advance a persistence timer; returns true when it reaches `limit`.
static bool persist(hf_real_t *t, bool cond, hf_real_t dt, hf_real_t limit)
{
    *t = cond ? *t + dt : HF_R(0.0);
    return cond && *t >= limit - HF_R(1e-6) * dt;
}

static hf_real_t finite_or_zero(hf_real_t v)
{
    return hf_isfinite(v) ? v : HF_R(0.0);
}

static void judge(hf_thrfault_t *self, const hf_thrfault_input_t *in, uint32_t i, hf_real_t cmd)
{
    const hf_thrfault_config_t *c = &self->cfg;
    /* the time this report stands for: the ticks since the previous one (feedback may come
     * slower than the ticks), at most 1 s (one report after a silence is one report) */
    const hf_real_t dt = hf_min(self->since_fb_s, hf_max(HF_R(1.0), self->dt_s));
    const hf_real_t rpm = in->fb_rpm[i], ang = in->fb_angle_rad[i], thr = in->fb_thrust_N[i];
    const hf_real_t cmd_ang = finite_or_zero(in->cmd_angle_rad[i]);
    if (!hf_isfinite(rpm) || !hf_isfinite(ang) || !hf_isfinite(thr)) {
        return; /* a non-finite report is not judged (the bridge counts it) */
    }
    const hf_real_t rating = self->rating_N[i];
    const hf_real_t exp_n = self->expected_N[i];
    const hf_real_t base = c->persist_s + self->settle_s[i];
    uint8_t found = 0U;
    hf_real_t t_found = HF_R(0.0);

    /* stopped: the thrust and the shaft speed both fall far short of what the command asks
     * (a derated drive keeps its speed, a stuck command keeps an old one) */
    const hf_real_t cmd_rpm = self->rpm_max[i] * hf_sqrt(hf_fabs(cmd) / rating);
    const bool stopped = hf_fabs(exp_n) > c->active_frac * rating &&
                         hf_fabs(thr) < HF_R(0.5) * hf_fabs(exp_n) &&
                         hf_fabs(rpm) < HF_R(0.5) * cmd_rpm;
    if (persist(&self->t_stop[i], stopped, dt, base)) {
        found |= (uint8_t)HF_THRFAULT_STOPPED;
        t_found = self->t_stop[i];
    }
    const hf_real_t miss = hf_fabs(thr - exp_n);
    const bool off = miss > c->follow_frac * hf_max(hf_fabs(exp_n), hf_fabs(thr)) &&
                     miss > c->follow_min_frac * rating;
    if (persist(&self->t_follow[i], off, dt, base)) {
        /* not following because it stopped: say so */
        found |= stopped ? (uint8_t)HF_THRFAULT_STOPPED : (uint8_t)HF_THRFAULT_NOT_FOLLOWING;
        t_found = hf_max(t_found, self->t_follow[i]);
    }
    if (self->turns[i] && (self->fault[i] & (uint8_t)HF_THRFAULT_STUCK_ANGLE) == 0U) {
        const hf_real_t err = hf_fabs(hf_wrap_pi(ang - self->angle_exp_rad[i]));
        /* two ticks of slew, plus the slew over the time since the previous report */
        const hf_real_t slack = self->slew_rad[i] * (HF_R(2.0) + dt / self->dt_s);
        const bool stuck = err > c->angle_tol_rad + slack;
        if (persist(&self->t_angle[i], stuck, dt, c->persist_s)) {
            found |= (uint8_t)HF_THRFAULT_STUCK_ANGLE;
            t_found = hf_max(t_found, self->t_angle[i]);
        }
    }
    /* frozen: nothing changed since the command moved noticeably */
    const bool same = self->have_fb && rpm == self->last_fb[i][0] && ang == self->last_fb[i][1] &&
                      thr == self->last_fb[i][2];
    if (!same) {
        self->cmd_at_change_N[i] = cmd;
        self->angle_at_change_rad[i] = cmd_ang;
        self->t_frozen[i] = HF_R(0.0);
    } else {
        const bool moved =
            hf_fabs(cmd - self->cmd_at_change_N[i]) > c->frozen_move_frac * rating ||
            (self->turns[i] &&
             hf_fabs(hf_wrap_pi(cmd_ang - self->angle_at_change_rad[i])) > c->angle_tol_rad);
        if (persist(&self->t_frozen[i], moved, dt, c->persist_s)) {
            found |= (uint8_t)HF_THRFAULT_FEEDBACK_FROZEN;
            t_found = hf_max(t_found, self->t_frozen[i]);
        }
    }
    self->last_fb[i][0] = rpm;
    self->last_fb[i][1] = ang;
    self->last_fb[i][2] = thr;
    if ((found & (uint8_t)~self->fault[i]) != 0U) {
        /* a new kind (also on a stuck azimuth still used at its angle) */
        if (self->fault[i] == 0U) {
            self->detect_s[i] = t_found;
        }
        self->fault[i] |= found;
        self->n_detected++;
        self->ok &= ~((hf_thr_mask_t)1U << i);
    }
}

hf_thr_mask_t hf_thrfault_step(hf_thrfault_t *self, const hf_thrfault_input_t *in)
{
    if (self == NULL || !self->configured) {
        return 0xffffffffU;
    }
    if (in == NULL) {
        return self->ok;
    }
    self->since_fb_s += self->dt_s;
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        const bool active = ((in->active >> i) & 1U) != 0U;
        hf_real_t cmd = active ? finite_or_zero(in->cmd_thrust_N[i]) : HF_R(0.0);
        cmd = hf_clamp(cmd, -self->rating_N[i], self->rating_N[i]);
        if (in->fb_new && !self->seeded[i] && hf_isfinite(in->fb_rpm[i]) &&
            hf_isfinite(in->fb_thrust_N[i])) {
            /* the drive's state as it reports it: the model starts there */
            self->n_exp_rps[i] = in->fb_rpm[i] / HF_R(60.0);
            self->expected_N[i] = in->fb_thrust_N[i];
            self->angle_exp_rad[i] = finite_or_zero(in->fb_angle_rad[i]);
            self->seeded[i] = true;
        }
        if (self->turns[i]) {
            /* the drive slews toward the command at its rate */
            const hf_real_t e =
                hf_wrap_pi(finite_or_zero(in->cmd_angle_rad[i]) - self->angle_exp_rad[i]);
            self->angle_exp_rad[i] += self->slew_rad[i] > HF_R(0.0)
                                          ? hf_clamp(e, -self->slew_rad[i], self->slew_rad[i])
                                          : e;
        }
        /* the drive's model: shaft speed at its acceleration limit, thrust lagging k n|n| */
        const hf_real_t k = self->k_N_s2[i];
        const hf_real_t n_cmd = cmd >= HF_R(0.0) ? hf_sqrt(cmd / k) : -hf_sqrt(-cmd / k);
        const hf_real_t n = self->n_exp_rps[i];
        self->n_exp_rps[i] = n + hf_clamp(n_cmd - n, -self->dn_rps[i], self->dn_rps[i]);
        const hf_real_t ne = self->n_exp_rps[i];
        const hf_real_t t_static = hf_clamp(k * ne * hf_fabs(ne), -self->rev_N[i], self->fwd_N[i]);
        self->expected_N[i] += (t_static - self->expected_N[i]) * self->lag[i];
        if (!in->fb_new) {
            continue;
        }
        /* A thruster whose only fault is a stuck angle may still be commanded (at that angle,
         * hf_controller_set_fixed_angle): its thrust and its feedback are still judged. */
        const bool out = (self->fault[i] & (uint8_t)~HF_THRFAULT_STUCK_ANGLE) != 0U;
        if (!active || out) {
            /* not commanded (or already out): keep the feedback for the frozen check only */
            self->t_stop[i] = self->t_follow[i] = self->t_angle[i] = HF_R(0.0);
            self->t_frozen[i] = HF_R(0.0);
            self->cmd_at_change_N[i] = cmd;
            self->angle_at_change_rad[i] = finite_or_zero(in->cmd_angle_rad[i]);
            self->last_fb[i][0] = in->fb_rpm[i];
            self->last_fb[i][1] = in->fb_angle_rad[i];
            self->last_fb[i][2] = in->fb_thrust_N[i];
            continue;
        }
        judge(self, in, i, cmd);
    }
    if (in->fb_new) {
        self->have_fb = true;
        self->since_fb_s = HF_R(0.0);
    }
    self->stuck_only = 0U;
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        if (self->fault[i] == (uint8_t)HF_THRFAULT_STUCK_ANGLE) {
            self->stuck_only |= (hf_thr_mask_t)1U << i;
        }
    }
    return self->ok;
}
