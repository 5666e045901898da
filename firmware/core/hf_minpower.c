/// @file hf_minpower.c
/// Minimum-power (Lagrange) allocation, [DP-tanker] eq. 19-25 and section 4: the public
/// functions, the factors of the ready set, and the search over the axis priority when a demand
/// is infeasible. The solvers live in hf_minpower_{closed,rudder,dual,active}.c
/// (hf_minpower_internal.h). See hf_minpower.h and docs/minpower.md.
#include "hf_minpower_internal.h"

static void rebuild_T(hf_minpower_t *self);

void hf_minpower_config_default(hf_minpower_config_t *cfg)
{
    if (cfg == NULL) {
        return;
    }
    cfg->rudder_mode = HF_MP_RUDDER_FREE;
    cfg->priority[0] = 2U; /* yaw kept first */
    cfg->priority[1] = 1U; /* then sway */
    cfg->priority[2] = 0U; /* surge yields first */
    cfg->general_only = false;
    cfg->work_budget = HF_MP_WORK_BUDGET;
}

static bool limits_ok(hf_real_t max_fwd, hf_real_t max_rev)
{
    return hf_isfinite(max_fwd) && hf_isfinite(max_rev) && max_fwd > HF_R(0.0) &&
           max_rev >= HF_R(0.0);
}

/* Geometry-only data of thruster i from its type, direction and rudder limits (init, and when a
 * fixed angle is set or released). */
static void thr_geometry(hf_minpower_t *self, uint32_t i)
{
    const hf_real_t d = self->dir[i];
    self->cdir[i] = hf_cos(d);
    self->sdir[i] = hf_sin(d);
    self->cast[i][0] = self->cdir[i];
    self->cast[i][1] = self->sdir[i];
    self->cast[i][2] = (self->px[i] * self->sdir[i] - self->py[i] * self->cdir[i]) / self->l_ref;
    self->tmin[i] = HF_R(0.0);
    self->tmax[i] = HF_R(0.0);
    if (self->type[i] == (uint8_t)HF_THR_MAIN_RUDDER) {
        const hf_real_t lim[2] = {self->amin[i], self->amax[i]};
        for (uint32_t k = 0; k < 2U; ++k) {
            self->rlim[i][k][0] = hf_cos(lim[k]);
            self->rlim[i][k][1] = hf_sin(lim[k]);
            self->blim[i][k][0] = hf_cos(d + lim[k]);
            self->blim[i][k][1] = hf_sin(d + lim[k]);
        }
        /* |limit| < 90 deg (checked at init; 0 for a fixed angle): cos > 0. */
        self->tmin[i] = self->rlim[i][0][1] / self->rlim[i][0][0];
        self->tmax[i] = self->rlim[i][1][1] / self->rlim[i][1][0];
    }
}

hf_status_t hf_minpower_init(hf_minpower_t *self, const hf_vessel_t *vessel,
                             const hf_minpower_config_t *cfg)
{
    if (self == NULL || vessel == NULL || vessel->n_thrusters > HF_MAX_THRUSTERS) {
        return HF_E_ARG;
    }
    hf_minpower_config_t c;
    if (cfg == NULL) {
        hf_minpower_config_default(&c);
    } else {
        c = *cfg;
    }
    if (c.rudder_mode != HF_MP_RUDDER_PAPER && c.rudder_mode != HF_MP_RUDDER_FREE) {
        return HF_E_ARG;
    }
    uint32_t seen = 0;
    for (uint32_t k = 0; k < HF_DOF; ++k) {
        if (c.priority[k] >= HF_DOF) {
            return HF_E_ARG;
        }
        seen |= 1U << c.priority[k];
    }
    if (seen != 7U) {
        return HF_E_ARG;
    }
    const hf_status_t st = hf_cfgmat_build(&self->T, vessel);
    if (st != HF_OK) {
        return st;
    }
    self->cfg = c;
    self->n_thr = vessel->n_thrusters;
    self->f_ref = HF_R(0.0);
    self->l_ref = HF_R(1.0);
    self->all_mask = 0;
    self->has_main = false;
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        const hf_thruster_cfg_t *th = &vessel->thr[i];
        self->type[i] = (uint8_t)th->type;
        self->max_fwd[i] = th->max_fwd_N;
        self->max_rev[i] = th->max_rev_N;
        self->dir[i] = th->direction_rad;
        self->amin[i] = th->angle_min_rad;
        self->amax[i] = th->angle_max_rad;
        self->px[i] = th->x_m;
        self->py[i] = th->y_m;
        if (self->T.thr_ncol[i] == 0U) {
            continue; /* vertical: not part of the horizontal problem */
        }
        if (!limits_ok(th->max_fwd_N, th->max_rev_N)) {
            return HF_E_RANGE;
        }
        if (th->type == HF_THR_MAIN_RUDDER) {
            const hf_real_t lim = HF_R(0.5) * HF_PI;
            if (!hf_isfinite(th->angle_min_rad) || !hf_isfinite(th->angle_max_rad) ||
                !(th->angle_min_rad <= th->angle_max_rad) || !(th->angle_min_rad > -lim) ||
                !(th->angle_max_rad < lim)) {
                return HF_E_RANGE;
            }
        }
        self->all_mask |= (hf_mask_t)1U << i;
        self->has_main = self->has_main || th->type == HF_THR_MAIN_RUDDER;
        self->f_ref = hf_max(self->f_ref, th->max_fwd_N);
        self->l_ref = hf_max(self->l_ref, hf_max(hf_fabs(th->x_m), hf_fabs(th->y_m)));
    }
    if (!(self->f_ref > HF_R(0.0))) {
        self->f_ref = HF_R(1.0); /* no horizontal thruster: step returns zero, flagged */
    }
    for (uint32_t j = 0; j < self->T.m; ++j) {
        self->coln[j][0] = self->T.t[0][j];
        self->coln[j][1] = self->T.t[1][j];
        self->coln[j][2] = self->T.t[2][j] / self->l_ref;
    }
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        self->type0[i] = self->type[i];
        self->dir0[i] = self->dir[i];
        self->amin0[i] = self->amin[i];
        self->amax0[i] = self->amax[i];
        thr_geometry(self, i);
    }
    self->T0 = self->T;
    self->fixed_mask = 0;
    hf_minpower_reset(self);
    return HF_OK;
}

/* Thruster i back to its own type, direction and limits (a fixed angle released). */
static void restore_free(hf_minpower_t *self, uint32_t i)
{
    self->type[i] = self->type0[i];
    self->dir[i] = self->dir0[i];
    self->amin[i] = self->amin0[i];
    self->amax[i] = self->amax0[i];
    thr_geometry(self, i);
}

void hf_minpower_reset(hf_minpower_t *self)
{
    if (self == NULL) {
        return;
    }
    for (uint32_t i = 0; i < self->n_thr && i < HF_MAX_THRUSTERS; ++i) {
        if (((self->fixed_mask >> i) & 1U) != 0U) {
            restore_free(self, i);
        }
    }
    if (self->fixed_mask != 0U) {
        self->fixed_mask = 0;
        rebuild_T(self);
    }
    self->valid = false;
    self->ready = self->all_mask;
    self->rank = 0;
    hf_minpower_counters_t z = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    self->err = z;
}

hf_status_t hf_minpower_set_limits(hf_minpower_t *self, uint32_t idx, hf_real_t max_fwd_N,
                                   hf_real_t max_rev_N)
{
    if (self == NULL || idx >= self->n_thr) {
        return HF_E_ARG;
    }
    if (!limits_ok(max_fwd_N, max_rev_N)) {
        return HF_E_RANGE;
    }
    self->max_fwd[idx] = max_fwd_N;
    self->max_rev[idx] = max_rev_N;
    self->valid = false;
    return HF_OK;
}

/* The internal T from the vessel's (T0): a fixed-angle azimuth has one axial column along its
 * stuck direction instead of its (fx, fy) pair; every other thruster its own columns. */
static void rebuild_T(hf_minpower_t *self)
{
    uint32_t m = 0;
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        const uint32_t nc0 = self->T0.thr_ncol[i];
        const uint32_t j0 = self->T0.thr_col[i];
        self->T.thr_col[i] = (uint8_t)m;
        self->T.thr_ncol[i] = (uint8_t)nc0;
        if (nc0 == 0U) {
            continue;
        }
        if (((self->fixed_mask >> i) & 1U) != 0U) {
            const hf_real_t ca = self->cdir[i];
            const hf_real_t sa = self->sdir[i];
            self->T.t[0][m] = ca;
            self->T.t[1][m] = sa;
            self->T.t[2][m] = self->px[i] * sa - self->py[i] * ca;
            self->T.col_thr[m] = (uint8_t)i;
            self->T.col_kind[m] = (uint8_t)HF_COL_AXIAL;
            self->T.thr_ncol[i] = 1U;
            m += 1U;
            continue;
        }
        for (uint32_t k = 0; k < nc0; ++k) {
            for (uint32_t r = 0; r < HF_DOF; ++r) {
                self->T.t[r][m] = self->T0.t[r][j0 + k];
            }
            self->T.col_thr[m] = self->T0.col_thr[j0 + k];
            self->T.col_kind[m] = self->T0.col_kind[j0 + k];
            m += 1U;
        }
    }
    self->T.m = m;
    for (uint32_t j = 0; j < m; ++j) {
        self->coln[j][0] = self->T.t[0][j];
        self->coln[j][1] = self->T.t[1][j];
        self->coln[j][2] = self->T.t[2][j] / self->l_ref;
    }
    self->valid = false;
}

hf_status_t hf_minpower_set_fixed_angle(hf_minpower_t *self, uint32_t idx, hf_real_t body_angle_rad)
{
    if (self == NULL || idx >= self->n_thr || self->type0[idx] != (uint8_t)HF_THR_AZIMUTH ||
        self->T0.thr_ncol[idx] != 2U) {
        return HF_E_ARG;
    }
    if (!hf_isfinite(body_angle_rad)) {
        return HF_E_RANGE;
    }
    const hf_real_t a = hf_wrap_pi(body_angle_rad);
    if (((self->fixed_mask >> idx) & 1U) != 0U && self->dir[idx] == a) {
        return HF_OK; /* unchanged: the factors stay */
    }
    /* A fixed thruster along the stuck direction: one axial column, [-max_rev, max_fwd]. */
    self->type[idx] = (uint8_t)HF_THR_FIXED;
    self->dir[idx] = a;
    thr_geometry(self, idx);
    self->fixed_mask |= (hf_mask_t)1U << idx;
    rebuild_T(self);
    return HF_OK;
}

hf_status_t hf_minpower_release_angle(hf_minpower_t *self, uint32_t idx)
{
    if (self == NULL || idx >= self->n_thr) {
        return HF_E_ARG;
    }
    if (((self->fixed_mask >> idx) & 1U) == 0U) {
        return HF_OK;
    }
    restore_free(self, idx);
    self->fixed_mask &= ~((hf_mask_t)1U << idx);
    rebuild_T(self);
    return HF_OK;
}

/* A result of the internal T back in the vessel's column order (T0): a fixed azimuth's axial
 * value t becomes its (fx, fy) = t (cos, sin) of its stuck direction. */
static void expand_f(const hf_minpower_t *self, hf_real_t f[HF_MAX_GEN])
{
    hf_real_t g[HF_MAX_GEN] = {HF_R(0.0)};
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        const uint32_t nc0 = self->T0.thr_ncol[i];
        const uint32_t j0 = self->T0.thr_col[i];
        const uint32_t j = self->T.thr_col[i];
        if (nc0 == 0U) {
            continue;
        }
        if (((self->fixed_mask >> i) & 1U) != 0U) {
            g[j0] = f[j] * self->cdir[i];
            g[j0 + 1U] = f[j] * self->sdir[i];
        } else {
            for (uint32_t k = 0; k < nc0; ++k) {
                g[j0 + k] = f[j + k];
            }
        }
    }
    for (uint32_t c = 0; c < HF_MAX_GEN; ++c) {
        f[c] = g[c];
    }
}

/* Rebuild W^-1, T W^-1 T^T and the closed-form gain W^-1 T^T (T W^-1 T^T)^-1 ([DP-tanker] eq. 23)
 * for the ready set. Called only when the mask or a limit changed. */
static void refactor(hf_minpower_t *self, hf_mask_t ready)
{
    hf_mat3_t minv;
    hf_mat3_t l;
    self->ready = ready & self->all_mask;
    for (uint32_t r = 0; r < HF_DOF; ++r) {
        for (uint32_t s = 0; s < HF_DOF; ++s) {
            self->mfull.m[r][s] = HF_R(0.0);
        }
    }
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        const hf_real_t q = self->max_fwd[i] / self->f_ref;
        self->winv[i] = q * q; /* W_jj = 1 / max_fwd^2, normalised */
        self->hi_n[i] = q;
        self->lo_n[i] = self->max_rev[i] / self->f_ref;
    }
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        self->wi[i] = HF_R(1.0) / self->winv[i];
        for (uint32_t k = 0; k < 6U; ++k) {
            self->mthr[i][k] = HF_R(0.0);
        }
    }
    self->n_act = 0;
    self->n_cols_thr = 0;
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        if (self->T.thr_ncol[i] != 0U) {
            self->n_cols_thr++;
            if (((self->ready >> i) & 1U) != 0U) {
                self->act[self->n_act++] = (uint8_t)i;
            }
        }
    }
    for (uint32_t j = 0; j < self->T.m; ++j) {
        const uint32_t i = self->T.col_thr[j];
        const hf_real_t *c = self->coln[j];
        const hf_real_t w = self->winv[i];
        self->fv[j] = HF_R(0.0);
        self->wc[j] = self->wi[i];
        self->mthr[i][0] += w * c[0] * c[0];
        self->mthr[i][1] += w * c[0] * c[1];
        self->mthr[i][2] += w * c[0] * c[2];
        self->mthr[i][3] += w * c[1] * c[1];
        self->mthr[i][4] += w * c[1] * c[2];
        self->mthr[i][5] += w * c[2] * c[2];
    }
    for (uint32_t j = 0; j < self->T.m; ++j) {
        const uint32_t i = self->T.col_thr[j];
        if (((self->ready >> i) & 1U) == 0U) {
            continue;
        }
        hf_real_t c[HF_DOF];
        tcol(self, j, c);
        add_outer(&self->mfull, c, self->winv[i]);
    }
    if (hf_chol3_factor(&self->mfull, MP_CHOL_TOL, &l) == HF_OK) {
        hf_chol3_inverse(&l, &minv);
        self->rank = HF_DOF;
    } else {
        self->rank = hf_sym3_pinv(&self->mfull, MP_EIG_TOL, &minv);
    }
    self->minv = minv;
    for (uint32_t j = 0; j < self->T.m; ++j) {
        const uint32_t i = self->T.col_thr[j];
        hf_real_t c[HF_DOF];
        tcol(self, j, c);
        for (uint32_t r = 0; r < HF_DOF; ++r) {
            hf_real_t s = HF_R(0.0);
            for (uint32_t k = 0; k < HF_DOF; ++k) {
                s += c[k] * minv.m[k][r];
            }
            self->pinv[j][r] = ((self->ready >> i) & 1U) != 0U ? self->winv[i] * s : HF_R(0.0);
        }
    }
    self->valid = true;
    self->err.refactor++;
}

static void ensure_factors(hf_minpower_t *self, hf_mask_t ready)
{
    if (!self->valid || (ready & self->all_mask) != self->ready) {
        refactor(self, ready);
    }
}

/* Per-axis upper bound of what the ready thrusters can produce (sum of each thruster's largest
 * contribution to the axis), normalised like to_norm. A demand beyond it is infeasible in that
 * axis whatever the others do, so clamping to it changes no answer; it keeps the bisection's
 * 2^-HF_MP_BISECT resolution relative to the capacity instead of to an absurd demand. */
static void axis_capacity(const hf_minpower_t *self, hf_real_t cap[HF_DOF])
{
    hf_real_t c[HF_DOF] = {HF_R(0.0), HF_R(0.0), HF_R(0.0)};
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        if (((self->ready >> i) & 1U) == 0U || self->T.thr_ncol[i] == 0U) {
            continue;
        }
        const uint32_t j = self->T.thr_col[i];
        const hf_real_t fmax = hf_max(self->max_fwd[i], self->max_rev[i]);
        for (uint32_t r = 0; r < HF_DOF; ++r) {
            hf_real_t g = hf_fabs(self->T.t[r][j]);
            if (self->T.thr_ncol[i] == 2U) {
                const hf_real_t a = self->T.t[r][j];
                const hf_real_t b = self->T.t[r][j + 1U];
                g = hf_sqrt(a * a + b * b);
            }
            c[r] += g * fmax;
        }
    }
    to_norm(self, c, cap);
}

/* Under-actuation (rank < 3): the part of tau the ready thrusters can produce, chosen by the
 * axis priority (lexicographic): the kept-first axis is met exactly when the range allows it,
 * the next one as far as it is still free, and the yielding axis takes what remains. */
static void priority_projection(const hf_minpower_t *self, const hf_real_t tn[HF_DOF],
                                hf_real_t out[HF_DOF])
{
    hf_real_t w[HF_DOF];
    hf_mat3_t v;
    const uint8_t *p = self->cfg.priority;
    out[0] = out[1] = out[2] = HF_R(0.0);
    if (self->rank == 0U) {
        return;
    }
    hf_sym3_eig(&self->mfull, w, &v);
    if (self->rank == 1U) {
        /* Range = span(b), b the leading eigenvector: meet the first axis b touches. */
        for (uint32_t k = 0; k < HF_DOF; ++k) {
            const uint32_t a = p[k];
            if (hf_fabs(v.m[a][0]) > MP_NORMAL_TOL) {
                const hf_real_t z = tn[a] / v.m[a][0];
                for (uint32_t r = 0; r < HF_DOF; ++r) {
                    out[r] = v.m[r][0] * z;
                }
                return;
            }
        }
        return;
    }
    /* rank 2: the range is the plane n . tau = 0, n the eigenvector of the zero eigenvalue.
     * Solve n . out = 0 for the lowest-priority axis n involves; keep the others. */
    const hf_real_t n[HF_DOF] = {v.m[0][2], v.m[1][2], v.m[2][2]};
    for (uint32_t r = 0; r < HF_DOF; ++r) {
        out[r] = tn[r];
    }
    for (uint32_t kr = 0; kr < HF_DOF; ++kr) {
        const uint32_t a = p[HF_DOF - 1U - kr]; /* lowest priority first */
        if (hf_fabs(n[a]) > MP_NORMAL_TOL) {
            hf_real_t s = HF_R(0.0);
            for (uint32_t r = 0; r < HF_DOF; ++r) {
                if (r != a) {
                    s += n[r] * tn[r];
                }
            }
            out[a] = -s / n[a];
            return;
        }
    }
}

static void zero_out(const hf_minpower_t *self, hf_minpower_output_t *out)
{
    out->m = self->T.m;
    for (uint32_t j = 0; j < HF_MAX_GEN; ++j) {
        out->f[j] = HF_R(0.0);
    }
    out->tau_achieved[0] = out->tau_achieved[1] = out->tau_achieved[2] = HF_R(0.0);
    out->cost = HF_R(0.0);
}

hf_real_t hf_minpower_cost(const hf_minpower_t *self, const hf_real_t f[HF_MAX_GEN])
{
    hf_real_t cost = HF_R(0.0);
    if (self == NULL || f == NULL) {
        return cost;
    }
    for (uint32_t j = 0; j < self->T0.m; ++j) {
        const hf_real_t q = f[j] / self->max_fwd[self->T0.col_thr[j]];
        cost += q * q;
    }
    return cost;
}

static void solve_eq_int(hf_minpower_t *self, const hf_real_t tau[HF_DOF], hf_mask_t ready_mask,
                         hf_minpower_output_t *out)
{
    if (self == NULL || out == NULL) {
        return;
    }
    out->m = self->T.m;
    out->flags = 0;
    out->iterations = 0;
    out->passes = 0;
    if (tau == NULL || !tau_finite(tau)) {
        zero_out(self, out);
        out->flags = HF_MP_FLAG_BAD_INPUT;
        return;
    }
    ensure_factors(self, ready_mask);
    hf_real_t tn[HF_DOF];
    to_norm(self, tau, tn);
    const hf_real_t fr = self->f_ref;
    hf_real_t cost = HF_R(0.0);
    for (uint32_t j = 0; j < self->T.m; ++j) {
        /* failed columns: their rows of pinv are zero, so is f */
        const hf_real_t v =
            self->pinv[j][0] * tn[0] + self->pinv[j][1] * tn[1] + self->pinv[j][2] * tn[2];
        out->f[j] = fr * v;
        cost += v * v * self->wc[j];
    }
    if (self->rank < HF_DOF) {
        out->flags |= HF_MP_FLAG_UNDERACTUATED;
    }
    out->iterations = 1;
    out->passes = 1;
    apply_T(self, out->f, out->tau_achieved); /* T f: differs from tau when rank < 3 */
    out->cost = cost;
}

static void step_int(hf_minpower_t *self, const hf_real_t tau[HF_DOF], hf_mask_t ready_mask,
                     hf_minpower_output_t *out)
{
    if (self == NULL || out == NULL) {
        return;
    }
    self->err.steps++;
    out->m = self->T.m;
    out->flags = 0;
    out->iterations = 0;
    out->passes = 0;
    out->work = 0;
    if (tau == NULL || !tau_finite(tau)) {
        zero_out(self, out);
        out->flags = HF_MP_FLAG_BAD_INPUT;
        self->err.bad_input++;
        return;
    }
    self->work_left = self->cfg.work_budget == 0U ? UINT32_MAX : self->cfg.work_budget;
    self->work_used = 0;
    self->budget_hit = false;
    ensure_factors(self, ready_mask);
    hf_real_t tn[HF_DOF];
    to_norm(self, tau, tn);
    if (self->ready == 0U || self->rank == 0U) {
        zero_out(self, out);
        out->flags = HF_MP_FLAG_NO_THRUSTER;
        if (inf_norm3(tn) > HF_R(0.0)) {
            out->flags |= HF_MP_FLAG_INFEASIBLE;
            self->err.infeasible++;
        }
        return;
    }
    if (self->rank == HF_DOF && !self->cfg.general_only) {
        if (hf_mp_fast_step(self, tau, tn, out)) {
            return;
        }
        if (self->cfg.rudder_mode == HF_MP_RUDDER_FREE && hf_mp_fast_exact(self, tn, out)) {
            out->work = self->work_used;
            return;
        }
    }
    zero_out(self, out);
    hf_real_t target[HF_DOF] = {tn[0], tn[1], tn[2]};
    uint32_t flags = 0;
    if (self->rank < HF_DOF) {
        priority_projection(self, tn, target);
        flags |= HF_MP_FLAG_UNDERACTUATED;
        self->err.underactuated++;
        const hf_real_t d[HF_DOF] = {target[0] - tn[0], target[1] - tn[1], target[2] - tn[2]};
        if (inf_norm3(d) > MP_FEAS_TOL * hf_max(HF_R(1.0), inf_norm3(tn))) {
            flags |= HF_MP_FLAG_INFEASIBLE; /* the part outside the range is given up */
        }
    }
    uint32_t pflags = 0;
    out->passes = 1;
    bool ok = hf_mp_run_pass(self, target, &pflags, &out->iterations);
    uint32_t best_flags = pflags;
    copy_f(self->best_f, self->pass_f, self->T.m);
    if (!ok) {
        /* Infeasible: the axes yield in reverse priority order. Find the first axis (from the
         * lowest priority) whose removal makes the rest feasible, then bisect on its scale;
         * then give the lower-priority axes yielded entirely what is still producible.
         * Under-actuated: the projected demand is scaled as a whole (it must stay in range). */
        hf_real_t t[HF_DOF] = {target[0], target[1], target[2]};
        hf_real_t cap[HF_DOF];
        axis_capacity(self, cap);
        if (self->rank == HF_DOF) {
            for (uint32_t r = 0; r < HF_DOF; ++r) {
                t[r] = hf_clamp(t[r], -cap[r], cap[r]);
            }
        } else { /* keep the projected demand in the range of T: scale it as a whole */
            hf_real_t sc = HF_R(1.0);
            for (uint32_t r = 0; r < HF_DOF; ++r) {
                if (hf_fabs(t[r]) > cap[r]) {
                    sc = hf_min(sc, cap[r] / hf_fabs(t[r]));
                }
            }
            for (uint32_t r = 0; r < HF_DOF; ++r) {
                t[r] *= sc;
            }
        }
        bool done = false;
        const hf_real_t t0[HF_DOF] = {t[0], t[1], t[2]}; /* the clamped demand */
        const uint32_t n_axes = self->rank < HF_DOF ? 1U : HF_DOF;
        for (uint32_t kr = 0; kr < n_axes && !done && !self->budget_hit; ++kr) {
            const uint32_t a = self->cfg.priority[n_axes - 1U - kr]; /* lowest first */
            hf_real_t base[HF_DOF] = {t[0], t[1], t[2]};
            hf_real_t scale_of[HF_DOF] = {HF_R(0.0), HF_R(0.0), HF_R(0.0)};
            if (n_axes == 1U) {
                scale_of[0] = scale_of[1] = scale_of[2] = HF_R(1.0);
                base[0] = base[1] = base[2] = HF_R(0.0);
            } else {
                scale_of[a] = HF_R(1.0);
                base[a] = HF_R(0.0);
            }
            pflags = 0;
            out->passes++;
            if (!hf_mp_run_pass(self, base, &pflags, &out->iterations)) {
                t[a] = HF_R(0.0); /* even without this axis: yield it entirely, go on */
                continue;
            }
            copy_f(self->best_f, self->pass_f, self->T.m);
            best_flags = pflags;
            hf_real_t lo = HF_R(0.0);
            hf_real_t hi = HF_R(1.0);
            for (uint32_t b = 0; b < HF_MP_BISECT && !self->budget_hit; ++b) {
                const hf_real_t mid = HF_R(0.5) * (lo + hi);
                hf_real_t tm[HF_DOF];
                for (uint32_t r = 0; r < HF_DOF; ++r) {
                    tm[r] = base[r] + scale_of[r] * mid * t[r];
                }
                pflags = 0;
                out->passes++;
                if (hf_mp_run_pass(self, tm, &pflags, &out->iterations)) {
                    lo = mid;
                    copy_f(self->best_f, self->pass_f, self->T.m);
                    best_flags = pflags;
                } else {
                    hi = mid;
                }
            }
            done = true;
            if (n_axes == HF_DOF) {
                t[a] = lo * t[a];
                /* Give-back (lexicographic priority): each axis yielded entirely above gets the
                 * largest share of its demand still producible with the higher-priority axes
                 * fixed, higher priority first. First its whole (clamped) demand in one pass;
                 * if that fails, HF_MP_GIVEBACK_BISECT bisection steps on its scale. */
                for (uint32_t kb = kr; kb-- > 0U && !self->budget_hit;) {
                    const uint32_t y = self->cfg.priority[n_axes - 1U - kb];
                    if (t0[y] == HF_R(0.0)) {
                        continue;
                    }
                    hf_real_t tm[HF_DOF] = {t[0], t[1], t[2]};
                    tm[y] = t0[y];
                    pflags = 0;
                    out->passes++;
                    if (hf_mp_run_pass(self, tm, &pflags, &out->iterations)) {
                        copy_f(self->best_f, self->pass_f, self->T.m);
                        best_flags = pflags;
                        t[y] = t0[y];
                        continue;
                    }
                    hf_real_t lo2 = HF_R(0.0);
                    hf_real_t hi2 = HF_R(1.0);
                    for (uint32_t b = 0; b < HF_MP_GIVEBACK_BISECT && !self->budget_hit; ++b) {
                        const hf_real_t mid = HF_R(0.5) * (lo2 + hi2);
                        tm[y] = mid * t0[y];
                        pflags = 0;
                        out->passes++;
                        if (hf_mp_run_pass(self, tm, &pflags, &out->iterations)) {
                            lo2 = mid;
                            copy_f(self->best_f, self->pass_f, self->T.m);
                            best_flags = pflags;
                        } else {
                            hi2 = mid;
                        }
                    }
                    t[y] = lo2 * t0[y];
                }
            }
        }
        flags |= HF_MP_FLAG_INFEASIBLE;
    }
    if ((flags & HF_MP_FLAG_INFEASIBLE) != 0U) {
        self->err.infeasible++;
    }
    flags |= best_flags;
    copy_f(out->f, self->best_f, self->T.m);
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        if (self->type[i] == (uint8_t)HF_THR_MAIN_RUDDER && ((self->ready >> i) & 1U) != 0U) {
            const uint32_t j = self->T.thr_col[i];
            const hf_real_t u =
                out->f[j] * hf_cos(self->dir[i]) + out->f[j + 1U] * hf_sin(self->dir[i]);
            if (u < HF_R(0.0)) {
                flags |= HF_MP_FLAG_ASTERN;
            }
        }
    }
    if ((flags & HF_MP_FLAG_SATURATED) != 0U) {
        self->err.saturated++;
    }
    if ((flags & HF_MP_FLAG_RUDDER_LIMIT) != 0U) {
        self->err.rudder_limited++;
    }
    if (self->budget_hit) {
        flags |= HF_MP_FLAG_BUDGET;
        self->err.budget++;
    }
    out->flags = flags;
    out->work = self->work_used;
    apply_T(self, out->f, out->tau_achieved);
    out->cost = hf_mp_cost(self, out->f);
}

void hf_minpower_step(hf_minpower_t *self, const hf_real_t tau[HF_DOF], hf_mask_t ready_mask,
                      hf_minpower_output_t *out)
{
    if (self == NULL || out == NULL) {
        return;
    }
    step_int(self, tau, ready_mask, out);
    if (self->fixed_mask != 0U) {
        expand_f(self, out->f);
        out->m = self->T0.m;
    }
}

void hf_minpower_solve_eq(hf_minpower_t *self, const hf_real_t tau[HF_DOF], hf_mask_t ready_mask,
                          hf_minpower_output_t *out)
{
    if (self == NULL || out == NULL) {
        return;
    }
    solve_eq_int(self, tau, ready_mask, out);
    if (self->fixed_mask != 0U) {
        expand_f(self, out->f);
        out->m = self->T0.m;
    }
}
