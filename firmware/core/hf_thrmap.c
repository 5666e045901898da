/// @file hf_thrmap.c
/// Generalised thrusts -> thruster commands ([DP-tanker] eq. 18, 24-25). See hf_thrmap.h.
#include "hf_thrmap.h"
#include "hf_math.h"

/// Angle span treated as full rotation (no sector limit), rad.
#define TM_FULL_ROTATION (HF_TWO_PI - HF_R(1e-3))
/// Relative excess over a rating below which a clamp is rounding and not flagged.
#define TM_FLAG_SLACK HF_R(1e-5)

static bool cfg_ok(const hf_thruster_cfg_t *th)
{
    if (th->type == HF_THR_VERTICAL) {
        return hf_isfinite(th->k_thrust_N_s2) && th->k_thrust_N_s2 > HF_R(0.0);
    }
    if (!hf_isfinite(th->max_fwd_N) || !hf_isfinite(th->max_rev_N) ||
        !hf_isfinite(th->k_thrust_N_s2) || !hf_isfinite(th->direction_rad)) {
        return false;
    }
    if (!(th->max_fwd_N > HF_R(0.0)) || !(th->max_rev_N >= HF_R(0.0)) ||
        !(th->k_thrust_N_s2 > HF_R(0.0))) {
        return false;
    }
    if (th->type == HF_THR_AZIMUTH || th->type == HF_THR_MAIN_RUDDER) {
        if (!hf_isfinite(th->angle_min_rad) || !hf_isfinite(th->angle_max_rad) ||
            !(th->angle_min_rad <= th->angle_max_rad)) {
            return false;
        }
    }
    return true;
}

hf_status_t hf_thrmap_init(hf_thrmap_t *self, const hf_vessel_t *vessel)
{
    if (self == NULL || vessel == NULL || vessel->n_thrusters > HF_MAX_THRUSTERS) {
        return HF_E_ARG;
    }
    const hf_status_t st = hf_cfgmat_build(&self->T, vessel);
    if (st != HF_OK) {
        return st;
    }
    for (uint32_t i = 0; i < vessel->n_thrusters; ++i) {
        if (!cfg_ok(&vessel->thr[i])) {
            return HF_E_RANGE;
        }
        self->thr[i] = vessel->thr[i];
    }
    self->n_thr = vessel->n_thrusters;
    hf_thrmap_reset(self);
    return HF_OK;
}

void hf_thrmap_reset(hf_thrmap_t *self)
{
    if (self == NULL) {
        return;
    }
    hf_thrmap_counters_t z = {0, 0, 0, 0};
    self->err = z;
}

hf_real_t hf_thrmap_speed_rps(hf_real_t thrust_N, hf_real_t k_thrust_N_s2)
{
    if (!hf_isfinite(thrust_N) || !hf_isfinite(k_thrust_N_s2) || !(k_thrust_N_s2 > HF_R(0.0))) {
        return HF_R(0.0);
    }
    /* Inverse of thrust = k n |n| ([DP-tanker] eq. 24-25, K from the bollard-pull test). */
    const hf_real_t n = hf_sqrt(hf_fabs(thrust_N) / k_thrust_N_s2);
    return thrust_N < HF_R(0.0) ? -n : n;
}

hf_real_t hf_thrmap_thrust_N(hf_real_t speed_rps, hf_real_t k_thrust_N_s2)
{
    if (!hf_isfinite(speed_rps) || !hf_isfinite(k_thrust_N_s2)) {
        return HF_R(0.0);
    }
    return k_thrust_N_s2 * speed_rps * hf_fabs(speed_rps);
}

/* Clamp a signed thrust into [-max_rev, max_fwd], flagging. */
static hf_real_t clamp_thrust(const hf_thruster_cfg_t *cfg, hf_real_t t, uint32_t *flags)
{
    /* Always clamp; flag only a real excess, not the rounding of a force exactly at its
     * rating (hypot of the allocator's components). */
    const hf_real_t slack = HF_R(1.0) + TM_FLAG_SLACK;
    if (t > cfg->max_fwd_N) {
        if (t > cfg->max_fwd_N * slack) {
            *flags |= HF_TM_FLAG_CLAMPED;
        }
        return cfg->max_fwd_N;
    }
    if (t < -cfg->max_rev_N) {
        if (t < -cfg->max_rev_N * slack) {
            *flags |= HF_TM_FLAG_CLAMPED;
        }
        return -cfg->max_rev_N;
    }
    return t;
}

/* Azimuth angle within its sector: full rotation wraps to [-pi, pi), a sector clamps. */
static hf_real_t azimuth_limit(const hf_thruster_cfg_t *cfg, hf_real_t a, uint32_t *flags)
{
    if (cfg->angle_max_rad - cfg->angle_min_rad >= TM_FULL_ROTATION) {
        return hf_wrap_pi(a);
    }
    /* Pick the 2 pi representative of a closest to the sector's centre, then clamp. */
    const hf_real_t mid = HF_R(0.5) * (cfg->angle_min_rad + cfg->angle_max_rad);
    const hf_real_t r = mid + hf_wrap_pi(a - mid);
    if (r < cfg->angle_min_rad || r > cfg->angle_max_rad) {
        *flags |= HF_TM_FLAG_ANGLE_LIM;
        return hf_clamp(r, cfg->angle_min_rad, cfg->angle_max_rad);
    }
    return r;
}

void hf_thrmap_one(const hf_thruster_cfg_t *cfg, hf_real_t fx_N, hf_real_t fy_N,
                   hf_real_t angle_now_rad, hf_thr_cmd_t *cmd)
{
    if (cmd == NULL) {
        return;
    }
    cmd->thrust_N = HF_R(0.0);
    cmd->angle_rad = HF_R(0.0);
    cmd->speed_rps = HF_R(0.0);
    cmd->flags = 0;
    if (cfg == NULL) {
        cmd->flags = HF_TM_FLAG_BAD_INPUT;
        return;
    }
    const hf_real_t now = hf_isfinite(angle_now_rad) ? angle_now_rad : HF_R(0.0);
    const bool rotating = cfg->type == HF_THR_AZIMUTH || cfg->type == HF_THR_MAIN_RUDDER;
    if (!hf_isfinite(fx_N) || (rotating && !hf_isfinite(fy_N))) {
        /* Zero thrust; hold the angle where it is (inside the limits). */
        cmd->flags = HF_TM_FLAG_BAD_INPUT;
        if (rotating) {
            uint32_t dummy = 0;
            cmd->angle_rad = cfg->type == HF_THR_AZIMUTH
                                 ? azimuth_limit(cfg, now, &dummy)
                                 : hf_clamp(now, cfg->angle_min_rad, cfg->angle_max_rad);
        }
        return;
    }
    uint32_t flags = 0;
    hf_real_t thrust = HF_R(0.0);
    hf_real_t angle = HF_R(0.0);
    switch (cfg->type) {
    case HF_THR_TUNNEL:
    case HF_THR_FIXED:
    case HF_THR_VERTICAL:
        thrust = clamp_thrust(cfg, fx_N, &flags);
        break;
    case HF_THR_AZIMUTH: {
        /* Body-frame force -> command frame (rotate by -direction_rad). */
        const hf_real_t cd = hf_cos(cfg->direction_rad);
        const hf_real_t sd = hf_sin(cfg->direction_rad);
        const hf_real_t u = fx_N * cd + fy_N * sd;
        const hf_real_t w = -fx_N * sd + fy_N * cd;
        const hf_real_t mag = hf_sqrt(u * u + w * w);
        if (!(mag > HF_R(0.0))) {
            angle = azimuth_limit(cfg, now, &flags); /* no thrust: do not slew */
            break;
        }
        const hf_real_t a = hf_atan2(w, u); /* [DP-tanker] eq. 18 */
        const hf_real_t slew = hf_fabs(hf_wrap_pi(a - now));
        if (slew > HF_R(0.5) * HF_PI && cfg->max_rev_N > HF_R(0.0) && mag <= cfg->max_rev_N) {
            /* Reverse instead of slewing more than 90 deg: same force, opposite shaft. */
            angle = a + HF_PI;
            thrust = -mag;
            flags |= HF_TM_FLAG_REVERSED;
        } else {
            angle = a;
            thrust = mag;
        }
        hf_real_t lim_angle = azimuth_limit(cfg, angle, &flags);
        if ((flags & HF_TM_FLAG_ANGLE_LIM) != 0U && (flags & HF_TM_FLAG_REVERSED) == 0U &&
            cfg->max_rev_N > HF_R(0.0)) {
            /* Outside a sector going forward: the reversed direction may be inside it. */
            uint32_t f2 = 0;
            const hf_real_t alt = azimuth_limit(cfg, a + HF_PI, &f2);
            if ((f2 & HF_TM_FLAG_ANGLE_LIM) == 0U) {
                flags &= ~HF_TM_FLAG_ANGLE_LIM;
                flags |= HF_TM_FLAG_REVERSED;
                lim_angle = alt;
                thrust = -mag;
            }
        }
        angle = lim_angle;
        thrust = clamp_thrust(cfg, thrust, &flags);
        break;
    }
    case HF_THR_MAIN_RUDDER: {
        const hf_real_t cd = hf_cos(cfg->direction_rad);
        const hf_real_t sd = hf_sin(cfg->direction_rad);
        const hf_real_t u = fx_N * cd + fy_N * sd;
        const hf_real_t w = -fx_N * sd + fy_N * cd;
        if (u < HF_R(0.0)) {
            /* Astern: thrust along the shaft only, rudder amidships (clamped into its range
             * in case the range excludes zero). */
            thrust = clamp_thrust(cfg, u, &flags);
            angle = hf_clamp(HF_R(0.0), cfg->angle_min_rad, cfg->angle_max_rad);
            flags |= HF_TM_FLAG_ASTERN;
            break;
        }
        const hf_real_t mag = hf_sqrt(u * u + w * w);
        if (!(mag > HF_R(0.0))) {
            angle = hf_clamp(now, cfg->angle_min_rad, cfg->angle_max_rad);
            break;
        }
        /* The virtual azimuth's angle is the rudder angle ([DP-tanker] Fig. 3). */
        const hf_real_t a = hf_atan2(w, u);
        angle = hf_clamp(a, cfg->angle_min_rad, cfg->angle_max_rad);
        if (angle != a) {
            flags |= HF_TM_FLAG_ANGLE_LIM;
        }
        thrust = clamp_thrust(cfg, mag, &flags);
        break;
    }
    case HF_THR_TYPE_COUNT:
    default:
        flags |= HF_TM_FLAG_BAD_INPUT;
        break;
    }
    cmd->thrust_N = thrust;
    cmd->angle_rad = angle;
    cmd->speed_rps = hf_thrmap_speed_rps(thrust, cfg->k_thrust_N_s2);
    cmd->flags = flags;
}

void hf_thrmap_step(hf_thrmap_t *self, const hf_real_t f[HF_MAX_GEN],
                    const hf_real_t angle_now_rad[HF_MAX_THRUSTERS], hf_thrmap_output_t *out)
{
    if (self == NULL || out == NULL) {
        return;
    }
    self->err.steps++;
    out->n = self->n_thr;
    out->flags = 0;
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        hf_thr_cmd_t *cmd = &out->cmd[i];
        const hf_real_t now = angle_now_rad != NULL ? angle_now_rad[i] : HF_R(0.0);
        const uint32_t nc = self->T.thr_ncol[i];
        if (nc == 0U) {
            cmd->thrust_N = HF_R(0.0);
            cmd->angle_rad = HF_R(0.0);
            cmd->speed_rps = HF_R(0.0);
            cmd->flags = HF_TM_FLAG_OFF;
        } else if (f == NULL) {
            hf_thrmap_one(&self->thr[i], (hf_real_t)NAN, HF_R(0.0), now, cmd);
        } else {
            const uint32_t j = self->T.thr_col[i];
            const hf_real_t fy = nc == 2U ? f[j + 1U] : HF_R(0.0);
            hf_thrmap_one(&self->thr[i], f[j], fy, now, cmd);
        }
        out->flags |= cmd->flags;
        if ((cmd->flags & (HF_TM_FLAG_CLAMPED | HF_TM_FLAG_ANGLE_LIM)) != 0U) {
            self->err.clamped++;
        }
        if ((cmd->flags & HF_TM_FLAG_REVERSED) != 0U) {
            self->err.reversed++;
        }
        if ((cmd->flags & HF_TM_FLAG_BAD_INPUT) != 0U) {
            self->err.bad_input++;
        }
    }
    for (uint32_t i = self->n_thr; i < HF_MAX_THRUSTERS; ++i) {
        out->cmd[i].thrust_N = HF_R(0.0);
        out->cmd[i].angle_rad = HF_R(0.0);
        out->cmd[i].speed_rps = HF_R(0.0);
        out->cmd[i].flags = HF_TM_FLAG_OFF;
    }
}
