/// @file hf_pid_q.c
/// Fixed-point PD + windowed integral (see hf_pid_q.h for the Q formats).
#include "hf_pid_q.h"
#include "hf_math.h"

/// g -> normalised mantissa and exponent; false when |g| >= 2^15 (or not finite). g = 0 (or
/// below 2^-32) gives mant 0.
static bool to_gain(hf_real_t g, hf_pid_q_gain_t *out)
{
    out->mant = 0;
    out->exp = -31;
    if (!hf_isfinite(g) || !(g >= HF_R(0.0))) {
        return false;
    }
    if (g < HF_R(2.3283064365386963e-10)) { /* 2^-32 */
        return true;
    }
    hf_real_t m = g;
    int32_t e = 0;
    /* Bounded: |g| in [2^-32, 2^15) needs at most 32 halvings or doublings. */
    while (m >= HF_R(1.0) && e < 16) {
        m *= HF_R(0.5);
        ++e;
    }
    while (m < HF_R(0.5) && e > -32) {
        m *= HF_R(2.0);
        --e;
    }
    if (e > 15) {
        return false;
    }
    if (e < -31) {
        return true; /* below the smallest exponent: zero */
    }
    /* m in [0.5, 1): mantissa round(m 2^31), at most 2^31 - 1. */
    const hf_real_t q = hf_floor(m * HF_R(2147483648.0) + HF_R(0.5));
    out->mant = q >= HF_R(2147483647.0) ? HF_Q31_MAX : (q31_t)q;
    out->exp = e;
    return true;
}

/// round(x * G 2^(s-31) * 2^16): x (a Q15 sample or a sum of them) times the gain, in Q31.
static int64_t apply(int64_t x, hf_pid_q_gain_t g)
{
    const int64_t p = x * (int64_t)g.mant;      /* |p| < 2^62 by the callers' bounds */
    const uint32_t sh = (uint32_t)(15 - g.exp); /* 0..46 */
    return sh == 0U ? p : hf_rshr64(p, sh);
}

static int64_t clamp64(int64_t x, int64_t lo, int64_t hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

hf_status_t hf_pid_q_init(hf_pid_q_t *self, const hf_pid_q_config_t *cfg)
{
    if (self == NULL) {
        return HF_E_ARG;
    }
    self->n_axes = 0;
    if (cfg == NULL) {
        return HF_E_ARG;
    }
    /* The real PID's checks (gains, dt, ti, n_axes, mode). */
    hf_pid_config_t pc = cfg->pid;
    for (uint32_t a = 0; a < HF_PID_MAX_AXES; ++a) {
        pc.tau_max[a] = a < pc.n_axes && a < HF_PID_MAX_AXES ? cfg->tau_fs[a] : HF_R(1.0);
    }
    hf_pid_t ref;
    const hf_status_t st = hf_pid_init(&ref, &pc);
    if (st != HF_OK) {
        return st;
    }
    if (ref.window_ticks > HF_PID_Q_MAX_WINDOW) {
        return HF_E_CAPACITY;
    }
    const hf_pid_config_t *c = &cfg->pid;
    for (uint32_t a = 0; a < c->n_axes; ++a) {
        const hf_real_t efs = cfg->e_fs[a], dfs = cfg->e_dot_fs[a], tfs = cfg->tau_fs[a];
        if (!hf_isfinite(efs) || !hf_isfinite(dfs) || !hf_isfinite(tfs)) {
            return HF_E_ARG;
        }
        if (!(efs > HF_R(0.0)) || !(dfs > HF_R(0.0)) || !(tfs > HF_R(0.0)) || c->fi_max[a] > tfs) {
            return HF_E_RANGE;
        }
        const hf_real_t gi = c->mode == HF_PID_PD ? HF_R(0.0) : c->ki[a] / c->ti_s * c->dt_s;
        if (!to_gain(c->kp[a] * efs / tfs, &self->kp[a]) ||
            !to_gain(c->kd[a] * dfs / tfs, &self->kd[a]) ||
            !to_gain(gi * efs / tfs, &self->ki[a])) {
            return HF_E_RANGE;
        }
        const hf_real_t fm = hf_floor(c->fi_max[a] / tfs * HF_R(2147483648.0) + HF_R(0.5));
        self->fi_max[a] = fm >= HF_R(2147483647.0) ? HF_Q31_MAX : (q31_t)fm;
    }
    self->mode = c->mode;
    self->window_ticks = ref.window_ticks;
    self->n_axes = c->n_axes;
    hf_pid_q_reset(self);
    return HF_OK;
}

void hf_pid_q_reset(hf_pid_q_t *self)
{
    self->tick_in_window = 0;
    self->n_sat_held = 0;
    self->n_windows = 0;
    for (uint32_t a = 0; a < HF_PID_MAX_AXES; ++a) {
        self->win_sum[a] = 0;
        self->f_i[a] = 0;
    }
}

static bool pushes(int64_t delta, int8_t dir)
{
    return (dir > 0 && delta > 0) || (dir < 0 && delta < 0);
}

void hf_pid_q_step(hf_pid_q_t *self, const hf_pid_q_input_t *in, hf_pid_q_output_t *out)
{
    const uint32_t n = self->n_axes;
    out->window_edge = false;
    for (uint32_t a = 0; a < HF_PID_MAX_AXES; ++a) {
        out->tau_q31[a] = 0;
        out->tau_q15[a] = 0;
        out->f_i[a] = 0;
    }
    if (self->mode == HF_PID_WINDOWED && n > 0U) {
        /* Eq. 16 at t = n T_I: F_I += (K_I/T_I) dt sum(e) over the window. */
        if (self->tick_in_window >= self->window_ticks) {
            for (uint32_t a = 0; a < n; ++a) {
                const int64_t inc = apply(self->win_sum[a], self->ki[a]);
                if (pushes(inc, in->sat_dir[a])) {
                    self->n_sat_held++;
                } else {
                    self->f_i[a] = (q31_t)clamp64((int64_t)self->f_i[a] + inc,
                                                  -(int64_t)self->fi_max[a], self->fi_max[a]);
                }
                self->win_sum[a] = 0;
            }
            self->tick_in_window = 0;
            self->n_windows++;
            out->window_edge = true;
        }
        for (uint32_t a = 0; a < n; ++a) {
            /* The sign of ki e is the sign of e (ki >= 0). */
            if (self->ki[a].mant != 0 && pushes((int64_t)in->e[a], in->sat_dir[a])) {
                self->n_sat_held++;
            } else {
                self->win_sum[a] += (int64_t)in->e[a];
            }
        }
        self->tick_in_window++;
    } else if (self->mode == HF_PID_CLASSIC) {
        for (uint32_t a = 0; a < n; ++a) {
            const int64_t d = apply((int64_t)in->e[a], self->ki[a]);
            /* Decided on the sign of e, as the real PID does, not on the rounded increment. */
            if (self->ki[a].mant != 0 && pushes((int64_t)in->e[a], in->sat_dir[a])) {
                self->n_sat_held++;
            } else {
                self->f_i[a] = (q31_t)clamp64((int64_t)self->f_i[a] + d, -(int64_t)self->fi_max[a],
                                              self->fi_max[a]);
            }
        }
    }
    for (uint32_t a = 0; a < n; ++a) {
        /* Each term below 2^46 in magnitude: the int64 sum cannot overflow. */
        const int64_t acc = apply((int64_t)in->e[a], self->kp[a]) +
                            apply((int64_t)in->e_dot[a], self->kd[a]) + (int64_t)self->f_i[a];
        out->tau_q31[a] = hf_sat_q31(acc);
        out->tau_q15[a] = hf_q15_from_q31(out->tau_q31[a]);
        out->f_i[a] = self->f_i[a];
    }
}
