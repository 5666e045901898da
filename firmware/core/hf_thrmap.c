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
    self->fixed = 0;
    for (uint32_t i = 0; i < HF_MAX_THRUSTERS; ++i) {
        self->fixed_angle_rad[i] = HF_R(0.0);
    }
    hf_thrmap_reset(self);
    return HF_OK;
}

hf_status_t hf_thrmap_set_fixed_angle(hf_thrmap_t *self, uint32_t idx, hf_real_t angle_rad)
{
    if (self == NULL || idx >= self->n_thr || self->thr[idx].type != HF_THR_AZIMUTH) {
        return HF_E_ARG;
    }
    if (!hf_isfinite(angle_rad)) {
        return HF_E_RANGE;
    }
    self->fixed_angle_rad[idx] = angle_rad;
    self->fixed |= (hf_thr_mask_t)1U << idx;
    return HF_OK;
}

hf_status_t hf_thrmap_release_angle(hf_thrmap_t *self, uint32_t idx)
{
    if (self == NULL || idx >= self->n_thr) {
        return HF_E_ARG;
    }
    self->fixed &= ~((hf_thr_mask_t)1U << idx);
    return HF_OK;
}

/* A fixed-angle azimuth: the thrust is the component of (fx, fy) along the angle it is at,
 * signed, within [-max_rev, max_fwd]; the angle is that angle (the allocator put f on that line).
 */
static void map_fixed(const hf_thruster_cfg_t *cfg, hf_real_t fx, hf_real_t fy, hf_real_t a,
                      hf_thr_cmd_t *cmd)
{
    cmd->flags = 0;
    if (!hf_isfinite(fx) || !hf_isfinite(fy)) {
        cmd->thrust_N = HF_R(0.0);
        cmd->speed_rps = HF_R(0.0);
        cmd->angle_rad = a;
        cmd->flags = HF_TM_FLAG_BAD_INPUT;
        return;
    }
    const hf_real_t b = cfg->direction_rad + a;
    const hf_real_t t = fx * hf_cos(b) + fy * hf_sin(b);
    const hf_real_t c = hf_clamp(t, -cfg->max_rev_N, cfg->max_fwd_N);
    if (c != t) {
        cmd->flags |= HF_TM_FLAG_CLAMPED;
    }
    cmd->thrust_N = c;
    cmd->angle_rad = a;
    cmd->speed_rps = hf_thrmap_speed_rps(c, cfg->k_thrust_N_s2);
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
        } else if (((self->fixed >> i) & 1U) != 0U) {
            const uint32_t j = self->T.thr_col[i];
            map_fixed(&self->thr[i], f != NULL ? f[j] : (hf_real_t)NAN,
                      f != NULL ? f[j + 1U] : HF_R(0.0), self->fixed_angle_rad[i], cmd);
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

static bool thr_rotates(const hf_thruster_cfg_t *th)
{
    return th->type == HF_THR_AZIMUTH || th->type == HF_THR_MAIN_RUDDER;
}

hf_status_t hf_thrlim_init(hf_thrlim_t *self, const hf_vessel_t *vessel, hf_real_t dt_s)
{
    if (self == NULL || vessel == NULL || vessel->n_thrusters > HF_MAX_THRUSTERS ||
        !hf_isfinite(dt_s) || !(dt_s > HF_R(0.0))) {
        return HF_E_ARG;
    }
    self->n_thr = 0;
    for (uint32_t i = 0; i < vessel->n_thrusters; ++i) {
        const hf_thruster_cfg_t *th = &vessel->thr[i];
        if (!cfg_ok(th) || !hf_isfinite(th->speed_rate_rps_s) ||
            !(th->speed_rate_rps_s > HF_R(0.0))) {
            return HF_E_RANGE;
        }
        if (thr_rotates(th) &&
            (!hf_isfinite(th->angle_rate_rad_s) || !(th->angle_rate_rad_s > HF_R(0.0)))) {
            return HF_E_RANGE;
        }
        self->thr[i] = *th;
        self->dn_max_rps[i] = th->speed_rate_rps_s * dt_s;
        self->da_max_rad[i] = thr_rotates(th) ? th->angle_rate_rad_s * dt_s : HF_R(0.0);
    }
    self->n_thr = vessel->n_thrusters;
    hf_thrlim_reset(self);
    return HF_OK;
}

void hf_thrlim_reset(hf_thrlim_t *self)
{
    if (self == NULL) {
        return;
    }
    for (uint32_t i = 0; i < HF_MAX_THRUSTERS; ++i) {
        self->prev_speed_rps[i] = HF_R(0.0);
        self->prev_angle_rad[i] = HF_R(0.0);
        if (i < self->n_thr && thr_rotates(&self->thr[i])) {
            self->prev_angle_rad[i] =
                hf_clamp(HF_R(0.0), self->thr[i].angle_min_rad, self->thr[i].angle_max_rad);
        }
    }
    self->limited = 0;
    self->fixed = 0;
}

void hf_thrlim_set_fixed(hf_thrlim_t *self, hf_thr_mask_t fixed)
{
    if (self != NULL) {
        self->fixed = fixed;
    }
}

void hf_thrlim_step(hf_thrlim_t *self, hf_thr_mask_t ready, hf_thrmap_output_t *out)
{
    if (self == NULL || out == NULL || out->n != self->n_thr) {
        return;
    }
    /* For Frama-C EVA (docs/eva.md): analyse each thruster on its own, else the speeds of all
     * thrusters merge and widen to infinity. No effect on compilers. */
    /*@ loop unroll HF_MAX_THRUSTERS; */
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        const hf_thruster_cfg_t *cfg = &self->thr[i];
        hf_thr_cmd_t *cmd = &out->cmd[i];
        const bool rot = thr_rotates(cfg);
        const hf_real_t a_prev = self->prev_angle_rad[i];
        if (((ready >> i) & 1U) == 0U) {
            /* Failed or withdrawn: zero at once, the angle where it was commanded. */
            cmd->thrust_N = HF_R(0.0);
            cmd->speed_rps = HF_R(0.0);
            cmd->angle_rad = rot ? a_prev : HF_R(0.0);
            self->prev_speed_rps[i] = HF_R(0.0);
            continue;
        }
        bool lim = false;
        /* Angle: at most da_max from the previous command. */
        hf_real_t angle = HF_R(0.0);
        if (rot && ((self->fixed >> i) & 1U) != 0U) {
            /* A fixed angle is where the drive is: not a slew to limit. */
            angle = hf_isfinite(cmd->angle_rad) ? cmd->angle_rad : a_prev;
        } else if (rot) {
            const hf_real_t want = hf_isfinite(cmd->angle_rad) ? cmd->angle_rad : a_prev;
            const bool full = cfg->type == HF_THR_AZIMUTH &&
                              cfg->angle_max_rad - cfg->angle_min_rad >= TM_FULL_ROTATION;
            /* A full-rotation azimuth goes the shorter way round; a sector or a rudder moves
             * straight within its range (both ends are inside it, so every point between is). */
            const hf_real_t d = full ? hf_wrap_pi(want - a_prev) : want - a_prev;
            const hf_real_t da = self->da_max_rad[i];
            if (d > da || d < -da) {
                const hf_real_t dam = da - HF_REAL_EPS * (hf_fabs(a_prev) + da); /* as speed */
                const hf_real_t step = d > HF_R(0.0) ? dam : -dam;
                angle = full ? hf_wrap_pi(a_prev + step)
                             : hf_clamp(a_prev + step, cfg->angle_min_rad, cfg->angle_max_rad);
                lim = true;
            } else {
                angle = want;
            }
        }
        /* Shaft speed: at most dn_max from the previous command; the thrust follows it. */
        const hf_real_t n_prev = self->prev_speed_rps[i];
        const hf_real_t n_want = hf_isfinite(cmd->speed_rps) ? cmd->speed_rps : n_prev;
        const hf_real_t dn = n_want - n_prev;
        const hf_real_t dn_max = self->dn_max_rps[i];
        hf_real_t n = n_want;
        hf_real_t thrust = hf_isfinite(cmd->thrust_N) ? cmd->thrust_N : HF_R(0.0);
        if (dn > dn_max || dn < -dn_max || !hf_isfinite(cmd->speed_rps)) {
            /* One rounding of the sum may add half an ulp of n: step short by one ulp so the
             * step actually commanded never exceeds dn_max (matters in float). */
            const hf_real_t step = dn_max - HF_REAL_EPS * (hf_fabs(n_prev) + dn_max);
            n = dn > dn_max ? n_prev + step : (dn < -dn_max ? n_prev - step : n_prev);
            thrust = hf_clamp(hf_thrmap_thrust_N(n, cfg->k_thrust_N_s2), -cfg->max_rev_N,
                              cfg->max_fwd_N);
            lim = lim || dn > dn_max || dn < -dn_max;
        }
        cmd->speed_rps = n;
        cmd->thrust_N = thrust;
        cmd->angle_rad = angle;
        if (lim) {
            cmd->flags |= HF_TM_FLAG_RATE_LIM;
            out->flags |= HF_TM_FLAG_RATE_LIM;
            self->limited++;
        }
        self->prev_speed_rps[i] = n;
        if (rot) {
            self->prev_angle_rad[i] = angle;
        }
    }
}

void hf_thrmap_generalised(const hf_thrmap_t *map, const hf_thrmap_output_t *out,
                           hf_real_t f[HF_MAX_GEN], hf_real_t tau[HF_DOF])
{
    if (map == NULL || out == NULL) {
        return;
    }
    hf_real_t g[HF_MAX_GEN] = {HF_R(0.0)}; /* an initialiser: Frama-C EVA sees it (docs/eva.md) */
    const uint32_t n = out->n < map->n_thr ? out->n : map->n_thr;
    for (uint32_t i = 0; i < n; ++i) {
        const uint32_t nc = map->T.thr_ncol[i];
        const uint32_t j = map->T.thr_col[i];
        const hf_thr_cmd_t *cmd = &out->cmd[i];
        if (nc == 2U) {
            const hf_real_t a = map->thr[i].direction_rad + cmd->angle_rad;
            g[j] = cmd->thrust_N * hf_cos(a);
            g[j + 1U] = cmd->thrust_N * hf_sin(a);
        } else if (nc == 1U) {
            g[j] = cmd->thrust_N;
        }
    }
    if (f != NULL) {
        for (uint32_t c = 0; c < HF_MAX_GEN; ++c) {
            f[c] = g[c];
        }
    }
    if (tau != NULL) {
        for (unsigned r = 0; r < HF_DOF; ++r) {
            hf_real_t s = HF_R(0.0);
            for (uint32_t c = 0; c < map->T.m; ++c) {
                s += map->T.t[r][c] * g[c];
            }
            tau[r] = s;
        }
    }
}
