/// @file hf_alloc.c
/// Thrust allocation through one interface (see hf_alloc.h).
#include "hf_alloc.h"
#include "hf_math.h"

/* The facade's flags are the minimum-power bits (same bit, same meaning): checked here so the
 * two headers cannot drift apart. C99: a negative array size fails the build. */
typedef char
    hf_alloc_flags_match_minpower[(HF_ALLOC_FLAG_SATURATED == HF_MP_FLAG_SATURATED &&
                                   HF_ALLOC_FLAG_INFEASIBLE == HF_MP_FLAG_INFEASIBLE &&
                                   HF_ALLOC_FLAG_RUDDER_LIMIT == HF_MP_FLAG_RUDDER_LIMIT &&
                                   HF_ALLOC_FLAG_ASTERN == HF_MP_FLAG_ASTERN &&
                                   HF_ALLOC_FLAG_UNDERACTUATED == HF_MP_FLAG_UNDERACTUATED &&
                                   HF_ALLOC_FLAG_BAD_INPUT == HF_MP_FLAG_BAD_INPUT &&
                                   HF_ALLOC_FLAG_NO_THRUSTER == HF_MP_FLAG_NO_THRUSTER &&
                                   HF_ALLOC_FLAG_BUDGET == HF_MP_FLAG_BUDGET)
                                      ? 1
                                      : -1];

static hf_thr_mask_t first_n(uint32_t n)
{
    return n >= 32U ? (hf_thr_mask_t)0xFFFFFFFFu : (hf_thr_mask_t)(((hf_thr_mask_t)1U << n) - 1U);
}

void hf_alloc_config_default(hf_alloc_config_t *cfg)
{
    if (cfg == NULL) {
        return;
    }
    cfg->method = HF_ALLOC_AUTO;
    hf_minpower_config_default(&cfg->mp);
    cfg->walsh_sat_mode = HF_WALSH_SAT_CLAMP;
    cfg->walsh_rel_tol = HF_WALSH_DEFAULT_TOL;
}

/* Walsh over the columns of T, with the options of the configuration (the axis priority is
 * the minimum-power one, highest first, so both methods give up the same axis first). */
static hf_status_t init_walsh(hf_alloc_t *self, const hf_vessel_t *vessel)
{
    hf_walsh_config_t *opt = &self->ws.walsh_opt;
    hf_walsh_config_default(opt, self->cm.m, HF_DOF);
    opt->rel_tol = self->cfg.walsh_rel_tol;
    opt->sat_mode = self->cfg.walsh_sat_mode;
    for (uint32_t k = 0; k < HF_DOF; ++k) {
        opt->priority[k] = self->cfg.mp.priority[k];
    }
    return hf_walsh_init_cfgmat(&self->u.walsh, &self->cm, vessel, opt);
}

hf_status_t hf_alloc_init(hf_alloc_t *self, const hf_vessel_t *vessel, const hf_alloc_config_t *cfg)
{
    if (self == NULL) {
        return HF_E_ARG;
    }
    self->configured = false;
    self->method = HF_ALLOC_MINPOWER;
    self->walsh_status = HF_E_NOT_WALSH;
    if (vessel == NULL || vessel->n_thrusters > HF_MAX_THRUSTERS) {
        return HF_E_ARG;
    }
    if (cfg == NULL) {
        hf_alloc_config_default(&self->cfg);
    } else {
        self->cfg = *cfg;
    }
    const hf_alloc_method_t am = self->cfg.method;
    if (am != HF_ALLOC_AUTO && am != HF_ALLOC_WALSH && am != HF_ALLOC_MINPOWER) {
        return HF_E_ARG;
    }
    hf_status_t st = hf_cfgmat_build(&self->cm, vessel);
    if (st != HF_OK) {
        return st;
    }
    /* The method choice (the only one in the code base). */
    if (am == HF_ALLOC_WALSH || am == HF_ALLOC_AUTO) {
        self->walsh_status = init_walsh(self, vessel);
        if (self->walsh_status == HF_OK) {
            self->method = HF_ALLOC_WALSH;
        } else if (am == HF_ALLOC_WALSH) {
            return self->walsh_status;
        }
    }
    if (self->method == HF_ALLOC_MINPOWER) {
        st = hf_minpower_init(&self->u.mp, vessel, &self->cfg.mp);
        if (st != HF_OK) {
            return st;
        }
    }
    st = hf_thrmap_init(&self->map, vessel);
    if (st != HF_OK) {
        return st;
    }
    self->all = first_n(vessel->n_thrusters);
    self->horizontal = 0;
    for (uint32_t i = 0; i < vessel->n_thrusters; ++i) {
        if (self->cm.thr_ncol[i] != 0U) {
            self->horizontal |= (hf_thr_mask_t)1U << i;
        }
    }
    self->configured = true;
    hf_alloc_reset(self);
    return HF_OK;
}

void hf_alloc_reset(hf_alloc_t *self)
{
    if (self == NULL || !self->configured) {
        return;
    }
    if (self->method == HF_ALLOC_WALSH) {
        hf_walsh_reset(&self->u.walsh);
    } else {
        hf_minpower_reset(&self->u.mp);
    }
    hf_thrmap_reset(&self->map);
    for (uint32_t i = 0; i < self->map.n_thr; ++i) {
        (void)hf_thrmap_release_angle(&self->map, i); /* minimum power's reset released them */
    }
    self->ready = self->all;
    self->have_ready = false;
    self->walsh_set_status = HF_OK;
    const hf_alloc_counters_t z = {0, 0, 0, 0, 0, 0, 0};
    self->err = z;
}

hf_status_t hf_alloc_set_fixed_angle(hf_alloc_t *self, uint32_t idx, hf_real_t angle_rad)
{
    if (self == NULL || !self->configured || idx >= self->map.n_thr ||
        self->map.thr[idx].type != HF_THR_AZIMUTH) {
        return HF_E_ARG;
    }
    if (self->method != HF_ALLOC_MINPOWER) {
        return HF_E_CONFIG; /* Walsh layouts have fixed thrusters only */
    }
    if (!hf_isfinite(angle_rad)) {
        return HF_E_RANGE;
    }
    const hf_real_t body = self->map.thr[idx].direction_rad + angle_rad;
    const hf_status_t st = hf_minpower_set_fixed_angle(&self->u.mp, idx, body);
    if (st != HF_OK) {
        return st;
    }
    return hf_thrmap_set_fixed_angle(&self->map, idx, angle_rad);
}

hf_status_t hf_alloc_release_angle(hf_alloc_t *self, uint32_t idx)
{
    if (self == NULL || !self->configured || idx >= self->map.n_thr) {
        return HF_E_ARG;
    }
    if (self->method == HF_ALLOC_MINPOWER) {
        (void)hf_minpower_release_angle(&self->u.mp, idx);
    }
    return hf_thrmap_release_angle(&self->map, idx);
}

hf_thr_mask_t hf_alloc_fixed_mask(const hf_alloc_t *self)
{
    return (self != NULL && self->configured) ? self->map.fixed : 0U;
}

hf_alloc_status_t hf_alloc_status_of(uint32_t flags)
{
    if ((flags & HF_ALLOC_FLAG_BAD_INPUT) != 0U) {
        return HF_ALLOC_ST_BAD_INPUT;
    }
    if ((flags & HF_ALLOC_FLAG_NO_THRUSTER) != 0U) {
        return HF_ALLOC_ST_NO_THRUSTER;
    }
    if ((flags & HF_ALLOC_FLAG_UNDERACTUATED) != 0U) {
        return HF_ALLOC_ST_UNDERACTUATED;
    }
    if ((flags & HF_ALLOC_FLAG_INFEASIBLE) != 0U) {
        return HF_ALLOC_ST_INFEASIBLE;
    }
    if ((flags & HF_ALLOC_FLAG_SATURATED) != 0U) {
        return HF_ALLOC_ST_SATURATED;
    }
    return HF_ALLOC_ST_OK;
}

const char *hf_alloc_status_str(hf_alloc_status_t st)
{
    switch (st) {
    case HF_ALLOC_ST_OK:
        return "ok";
    case HF_ALLOC_ST_SATURATED:
        return "saturated";
    case HF_ALLOC_ST_INFEASIBLE:
        return "infeasible";
    case HF_ALLOC_ST_UNDERACTUATED:
        return "underactuated";
    case HF_ALLOC_ST_NO_THRUSTER:
        return "no_thruster";
    case HF_ALLOC_ST_BAD_INPUT:
        return "bad_input";
    }
    return "?";
}

const char *hf_alloc_flag_str(uint32_t k)
{
    static const char *const k_names[HF_ALLOC_FLAG_COUNT] = {
        "saturated",     "infeasible", "rudder_limit", "astern",
        "underactuated", "bad_input",  "no_thruster",  "budget"};
    return k < HF_ALLOC_FLAG_COUNT ? k_names[k] : NULL;
}

/* Walsh: one Walsh thruster per column; readiness -> failed columns when it changes. */
static uint32_t step_walsh(hf_alloc_t *self, const hf_real_t tau[HF_DOF], hf_thr_mask_t ready,
                           hf_alloc_output_t *out)
{
    hf_walsh_output_t *wo = &self->ws.walsh;
    hf_walsh_step(&self->u.walsh, tau, wo);
    const uint32_t n = self->u.walsh.n;
    for (uint32_t c = 0; c < HF_MAX_GEN; ++c) {
        out->f[c] = c < n ? wo->f_N[c] : HF_R(0.0);
    }
    for (unsigned j = 0; j < HF_DOF; ++j) {
        out->tau_achieved[j] = wo->tau_achieved[j];
    }
    out->iterations = 1U;
    out->passes = 1U;
    out->work = 0U;
    if (wo->status == HF_E_ARG) {
        return HF_ALLOC_FLAG_BAD_INPUT;
    }
    if ((ready & self->horizontal) == 0U) {
        /* Every column failed: zero thrust (the fallback's K is zero), as minimum power says. */
        const bool zero = tau[0] == HF_R(0.0) && tau[1] == HF_R(0.0) && tau[2] == HF_R(0.0);
        return HF_ALLOC_FLAG_NO_THRUSTER | (zero ? 0U : HF_ALLOC_FLAG_INFEASIBLE);
    }
    return (wo->saturated != 0U ? HF_ALLOC_FLAG_SATURATED : 0U) |
           (wo->status == HF_E_UNDERACTUATED ? HF_ALLOC_FLAG_UNDERACTUATED : 0U);
}

/* Minimum power: takes the thruster mask itself; its flags are the facade's bits. */
static uint32_t step_minpower(hf_alloc_t *self, const hf_real_t tau[HF_DOF], hf_thr_mask_t ready,
                              hf_alloc_output_t *out)
{
    hf_minpower_output_t *mo = &self->ws.mp;
    hf_minpower_step(&self->u.mp, tau, ready, mo);
    const uint32_t m = mo->m;
    for (uint32_t c = 0; c < HF_MAX_GEN; ++c) {
        out->f[c] = c < m ? mo->f[c] : HF_R(0.0);
    }
    for (unsigned j = 0; j < HF_DOF; ++j) {
        out->tau_achieved[j] = mo->tau_achieved[j];
    }
    out->iterations = mo->iterations;
    out->passes = mo->passes;
    out->work = mo->work;
    return mo->flags;
}

void hf_alloc_step(hf_alloc_t *self, const hf_alloc_input_t *in, hf_alloc_output_t *out)
{
    if (self == NULL || in == NULL || out == NULL) {
        return;
    }
    if (!self->configured) {
        out->m = 0;
        for (uint32_t c = 0; c < HF_MAX_GEN; ++c) {
            out->f[c] = HF_R(0.0);
        }
        for (uint32_t i = 0; i < HF_MAX_THRUSTERS; ++i) {
            out->thr.cmd[i].thrust_N = HF_R(0.0);
            out->thr.cmd[i].angle_rad = HF_R(0.0);
            out->thr.cmd[i].speed_rps = HF_R(0.0);
            out->thr.cmd[i].flags = HF_TM_FLAG_OFF;
        }
        out->thr.n = 0;
        out->thr.flags = 0;
        out->tau_achieved[0] = out->tau_achieved[1] = out->tau_achieved[2] = HF_R(0.0);
        out->flags = HF_ALLOC_FLAG_BAD_INPUT;
        out->status = HF_ALLOC_ST_BAD_INPUT;
        out->iterations = 0;
        out->passes = 0;
        out->work = 0;
        return;
    }
    self->err.steps++;
    const hf_thr_mask_t ready = in->ready & self->all;
    if (!self->have_ready || ready != self->ready) {
        if (self->have_ready) {
            self->err.ready_changes++;
        }
        if (self->method == HF_ALLOC_WALSH) {
            /* Walsh works on columns: convert, never cast (hf_types.h). */
            const hf_col_mask_t failed = hf_cfgmat_columns_of(&self->cm, self->all & ~ready);
            self->walsh_set_status = hf_walsh_set_failed(&self->u.walsh, failed);
        }
        self->ready = ready;
        self->have_ready = true;
    }
    /* A non-finite tau is refused by either method itself (zero thrust, BAD_INPUT). */
    out->m = self->cm.m;
    const uint32_t flags = self->method == HF_ALLOC_WALSH
                               ? step_walsh(self, in->tau, ready, out)
                               : step_minpower(self, in->tau, ready, out);
    out->flags = flags;
    out->status = hf_alloc_status_of(flags);
    hf_thrmap_step(&self->map, out->f, in->angle_rad, &out->thr);
    /* A thruster not ready is off in this very call, whatever the mapping made of f = 0. */
    const hf_thr_mask_t off = self->all & ~ready;
    if (off != 0U) {
        for (uint32_t i = 0; i < HF_MAX_THRUSTERS; ++i) {
            if (((off >> i) & 1U) != 0U) {
                out->thr.cmd[i].thrust_N = HF_R(0.0);
                out->thr.cmd[i].speed_rps = HF_R(0.0);
            }
        }
    }
    self->err.saturated += (flags & HF_ALLOC_FLAG_SATURATED) != 0U ? 1U : 0U;
    self->err.infeasible += (flags & HF_ALLOC_FLAG_INFEASIBLE) != 0U ? 1U : 0U;
    self->err.underactuated += (flags & HF_ALLOC_FLAG_UNDERACTUATED) != 0U ? 1U : 0U;
    self->err.no_thruster += (flags & HF_ALLOC_FLAG_NO_THRUSTER) != 0U ? 1U : 0U;
    self->err.bad_input += (flags & HF_ALLOC_FLAG_BAD_INPUT) != 0U ? 1U : 0U;
}
