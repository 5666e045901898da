/// @file hf_pid.c
/// PD + windowed anti-windup integral ([DP-tanker] eq. 16) and plain PID (eq. 15).
#include "hf_pid.h"
#include "hf_math.h"

static bool finite_nonneg(hf_real_t x)
{
    return hf_isfinite(x) && x >= HF_R(0.0);
}

hf_status_t hf_pid_init(hf_pid_t *self, const hf_pid_config_t *cfg)
{
    if (self == NULL) {
        return HF_E_ARG;
    }
    self->window_ticks = 0;
    if (cfg == NULL || cfg->n_axes < 1U || cfg->n_axes > HF_PID_MAX_AXES ||
        (cfg->mode != HF_PID_WINDOWED && cfg->mode != HF_PID_CLASSIC && cfg->mode != HF_PID_PD) ||
        !hf_isfinite(cfg->dt_s) || !hf_isfinite(cfg->ti_s)) {
        return HF_E_ARG;
    }
    if (!(cfg->dt_s > HF_R(0.0)) || !(cfg->ti_s >= cfg->dt_s)) {
        return HF_E_RANGE;
    }
    for (uint32_t a = 0; a < cfg->n_axes; ++a) {
        if (!hf_isfinite(cfg->kp[a]) || !hf_isfinite(cfg->kd[a]) || !hf_isfinite(cfg->ki[a]) ||
            !hf_isfinite(cfg->fi_max[a]) || !hf_isfinite(cfg->tau_max[a])) {
            return HF_E_ARG;
        }
        if (!finite_nonneg(cfg->kp[a]) || !finite_nonneg(cfg->kd[a]) ||
            !finite_nonneg(cfg->ki[a]) || !(cfg->fi_max[a] > HF_R(0.0)) ||
            !(cfg->tau_max[a] > HF_R(0.0))) {
            return HF_E_RANGE;
        }
    }
    const hf_real_t ticks = hf_floor(cfg->ti_s / cfg->dt_s + HF_R(0.5));
    if (!(ticks >= HF_R(1.0)) || ticks > HF_R(4.0e9)) {
        return HF_E_RANGE;
    }
    self->cfg = *cfg;
    for (uint32_t a = 0; a < HF_PID_MAX_AXES; ++a) {
        /* A window sum whose increment would exceed 2 fi_max carries no information. */
        self->win_lim[a] = (a < cfg->n_axes && cfg->ki[a] > HF_R(0.0))
                               ? HF_R(2.0) * cfg->fi_max[a] * cfg->ti_s / cfg->ki[a]
                               : HF_R(0.0);
        if (!hf_isfinite(self->win_lim[a])) {
            self->win_lim[a] = HF_R(1.0e30);
        }
    }
    hf_pid_reset(self);
    self->window_ticks = (uint32_t)ticks;
    return HF_OK;
}

void hf_pid_reset(hf_pid_t *self)
{
    self->tick_in_window = 0;
    self->n_bad_input = 0;
    self->n_sat_held = 0;
    self->n_windows = 0;
    for (uint32_t a = 0; a < HF_PID_MAX_AXES; ++a) {
        self->win_sum[a] = HF_R(0.0);
        self->f_i[a] = HF_R(0.0);
        self->last_tau[a] = HF_R(0.0);
    }
}

/// True when adding `delta` to F_I moves it further in the saturated direction `dir`.
static bool pushes_into_saturation(hf_real_t delta, int8_t dir)
{
    return (dir > 0 && delta > HF_R(0.0)) || (dir < 0 && delta < HF_R(0.0));
}

void hf_pid_step(hf_pid_t *self, const hf_pid_input_t *in, hf_pid_output_t *out)
{
    const hf_pid_config_t *c = &self->cfg;
    const uint32_t n = self->window_ticks == 0U ? 0U : c->n_axes;
    out->window_edge = false;
    for (uint32_t a = 0; a < HF_PID_MAX_AXES; ++a) {
        out->tau[a] = HF_R(0.0);
        out->f_i[a] = HF_R(0.0);
    }
    if (n == 0U) {
        return;
    }
    bool valid = true;
    for (uint32_t a = 0; a < n; ++a) {
        valid = valid && hf_isfinite(in->e[a]) && hf_isfinite(in->e_dot[a]);
    }
    if (!valid) {
        self->n_bad_input++;
        for (uint32_t a = 0; a < n; ++a) {
            out->tau[a] = self->last_tau[a];
            out->f_i[a] = self->f_i[a];
        }
        return;
    }

    if (c->mode == HF_PID_WINDOWED) {
        /* Eq. 16: at t = n T_I (the window holds window_ticks samples, taken at the ticks of
         * [t - T_I, t)), F_I += (K_I / T_I) * integral of e over the window; held otherwise. */
        if (self->tick_in_window >= self->window_ticks) {
            for (uint32_t a = 0; a < n; ++a) {
                const hf_real_t inc = c->ki[a] / c->ti_s * self->win_sum[a];
                if (pushes_into_saturation(inc, in->sat_dir[a])) {
                    self->n_sat_held++;
                } else {
                    self->f_i[a] = hf_clamp(self->f_i[a] + inc, -c->fi_max[a], c->fi_max[a]);
                }
                self->win_sum[a] = HF_R(0.0);
            }
            self->tick_in_window = 0;
            self->n_windows++;
            out->window_edge = true;
        }
        for (uint32_t a = 0; a < n; ++a) {
            if (pushes_into_saturation(c->ki[a] * in->e[a], in->sat_dir[a])) {
                self->n_sat_held++;
            } else {
                /* Bounded so that even a float overflow of huge errors cannot reach inf. */
                self->win_sum[a] = hf_clamp(self->win_sum[a] + in->e[a] * c->dt_s,
                                            -self->win_lim[a], self->win_lim[a]);
            }
        }
        self->tick_in_window++;
    } else if (c->mode == HF_PID_CLASSIC) {
        /* Eq. 15 with rate gain K_I / T_I; rectangle rule, clamped to +-fi_max. */
        for (uint32_t a = 0; a < n; ++a) {
            const hf_real_t delta = c->ki[a] / c->ti_s * in->e[a] * c->dt_s;
            if (pushes_into_saturation(delta, in->sat_dir[a])) {
                self->n_sat_held++;
            } else {
                self->f_i[a] = hf_clamp(self->f_i[a] + delta, -c->fi_max[a], c->fi_max[a]);
            }
        }
    }

    for (uint32_t a = 0; a < n; ++a) {
        const hf_real_t tau = c->kp[a] * in->e[a] + c->kd[a] * in->e_dot[a] + self->f_i[a];
        /* Finite but huge inputs can overflow (in float: inf - inf = NaN); such a tick holds
         * the previous output instead of letting hf_clamp turn NaN into -tau_max. */
        if (hf_isfinite(tau)) {
            self->last_tau[a] = hf_clamp(tau, -c->tau_max[a], c->tau_max[a]);
        } else {
            self->n_bad_input++;
        }
        out->tau[a] = self->last_tau[a];
        out->f_i[a] = self->f_i[a];
    }
}

void hf_pid_cp_error(const hf_pid_cp_input_t *in, hf_pid_input_t *out)
{
    const hf_real_t *eta_d = in->eta_d;
    const hf_real_t *eta_d_dot = in->eta_d_dot;
    const hf_real_t *eta = in->eta;
    const hf_real_t *nu = in->nu;
    const hf_real_t *cp = in->cp_m;
    hf_real_t *e = out->e;
    hf_real_t *e_dot = out->e_dot;
    const hf_real_t c = hf_cos(eta[2]);
    const hf_real_t s = hf_sin(eta[2]);
    /* Control point in the earth frame: p_cp = p + R(psi) cp ([DP-tanker] eq. 1 rotation). */
    const hf_real_t px = eta[0] + c * cp[0] - s * cp[1];
    const hf_real_t py = eta[1] + s * cp[0] + c * cp[1];
    const hf_real_t ex = eta_d[0] - px;
    const hf_real_t ey = eta_d[1] - py;
    /* Eq. 14 rotated into {b}: e_b = R^T e_n. */
    e[0] = c * ex + s * ey;
    e[1] = -s * ex + c * ey;
    e[2] = hf_wrap_pi(eta_d[2] - eta[2]);
    /* Body velocity of the control point: v + r x cp. */
    const hf_real_t ucp = nu[0] - nu[2] * cp[1];
    const hf_real_t vcp = nu[1] + nu[2] * cp[0];
    e_dot[0] = c * eta_d_dot[0] + s * eta_d_dot[1] - ucp;
    e_dot[1] = -s * eta_d_dot[0] + c * eta_d_dot[1] - vcp;
    e_dot[2] = eta_d_dot[2] - nu[2];
}
