/// @file hf_minpower.c
/// Minimum-power (Lagrange) allocation, [DP-tanker] eq. 19-25 and section 4. See hf_minpower.h and
/// docs/minpower.md for the method, the rudder procedure and the saturation / priority rules.
///
/// Internally everything is non-dimensional so that one source is accurate in float and double:
/// forces are divided by f_ref (largest rating), moments by f_ref * l_ref (largest arm). Then
/// the normalised T W^-1 T^T has entries of order one.
#include "hf_minpower.h"
#include "hf_linalg.h"
#include "hf_math.h"

#if HF_REAL_IS_FLOAT
#define MP_CHOL_TOL HF_R(1e-6) ///< relative Cholesky pivot below which T W^-1 T^T is singular
#define MP_EIG_TOL  HF_R(1e-5) ///< relative eigenvalue treated as zero in the pseudo-inverse
#define MP_FEAS_TOL HF_R(3e-5) ///< normalised residual of T f = tau still called "met"
#define MP_SAT_TOL  HF_R(1e-6) ///< relative excess over a limit that counts as a violation
#else
#define MP_CHOL_TOL HF_R(1e-12)
#define MP_EIG_TOL  HF_R(1e-10)
#define MP_FEAS_TOL HF_R(1e-9)
#define MP_SAT_TOL  HF_R(1e-12)
#endif
#if HF_REAL_IS_FLOAT
#define MP_NEWTON_MU HF_R(1e-6) ///< Levenberg damping of the dual Newton step, relative
#define MP_SEP_TOL   HF_R(1e-4) ///< relative margin of the infeasibility certificate
#else
#define MP_NEWTON_MU HF_R(1e-12)
#define MP_SEP_TOL   HF_R(1e-8)
#endif
#define MP_NEWTON_LS 30U ///< Armijo halvings per dual Newton step
#if HF_REAL_IS_FLOAT
#define MP_G_TOL HF_R(1e-5) ///< relative rounding of the dual value g
#else
#define MP_G_TOL HF_R(1e-12)
#endif
/// Below this normalised magnitude a virtual azimuth's angle is meaningless (in the cone).
#define MP_TINY HF_R(1e-9)
/// Components of a null-space normal smaller than this are taken as zero (under-actuation).
#define MP_NORMAL_TOL HF_R(1e-3)

#if HF_MP_MAX_ITER < 2 * HF_MAX_THRUSTERS + 1
#error "HF_MP_MAX_ITER must cover one fix per thruster plus the rudder mode changes"
#endif

static void copy_f(hf_real_t dst[HF_MAX_GEN], const hf_real_t src[HF_MAX_GEN], uint32_t m);

/// Per-thruster mode within one pass.
enum {
    MODE_OFF = 0,    ///< failed or no column: exactly zero
    MODE_AXIAL = 1,  ///< tunnel / fixed: its one column, bounds [-max_rev, max_fwd]
    MODE_AZ = 2,     ///< azimuth, or main propeller inside its rudder cone: (fx, fy) free
    MODE_DIR = 3,    ///< main propeller: magnitude free along the clamped angle, [0, max_fwd]
    MODE_ASTERN = 4, ///< main propeller along its shaft, [-max_rev, max_fwd] (astern: -x only)
    MODE_FIXED = 5   ///< removed from the problem at the value in fix[]
};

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
}

static bool limits_ok(hf_real_t max_fwd, hf_real_t max_rev)
{
    return hf_isfinite(max_fwd) && hf_isfinite(max_rev) && max_fwd > HF_R(0.0) &&
           max_rev >= HF_R(0.0);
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
    if (c.rudder_mode != HF_MP_RUDDER_SEED && c.rudder_mode != HF_MP_RUDDER_FREE) {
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
        const hf_real_t d = self->dir[i];
        self->cdir[i] = hf_cos(d);
        self->sdir[i] = hf_sin(d);
        self->cast[i][0] = self->cdir[i];
        self->cast[i][1] = self->sdir[i];
        self->cast[i][2] =
            (self->px[i] * self->sdir[i] - self->py[i] * self->cdir[i]) / self->l_ref;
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
            /* |limit| < 90 deg (checked above): cos > 0. */
            self->tmin[i] = self->rlim[i][0][1] / self->rlim[i][0][0];
            self->tmax[i] = self->rlim[i][1][1] / self->rlim[i][1][0];
        }
    }
    hf_minpower_reset(self);
    return HF_OK;
}

void hf_minpower_reset(hf_minpower_t *self)
{
    if (self == NULL) {
        return;
    }
    self->valid = false;
    self->ready = self->all_mask;
    self->rank = 0;
    hf_minpower_counters_t z = {0, 0, 0, 0, 0, 0, 0};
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

/* Normalised column j of T (moment row divided by l_ref). */
static void tcol(const hf_minpower_t *self, uint32_t j, hf_real_t c[HF_DOF])
{
    c[0] = self->coln[j][0];
    c[1] = self->coln[j][1];
    c[2] = self->coln[j][2];
}

/* Normalised column of a thrust at body angle a from thruster i's position. */
static void angle_col(const hf_minpower_t *self, uint32_t i, hf_real_t a, hf_real_t c[HF_DOF])
{
    const hf_real_t ca = hf_cos(a);
    const hf_real_t sa = hf_sin(a);
    c[0] = ca;
    c[1] = sa;
    c[2] = (self->px[i] * sa - self->py[i] * ca) / self->l_ref;
}

static void add_outer(hf_mat3_t *m, const hf_real_t c[HF_DOF], hf_real_t w)
{
    for (uint32_t r = 0; r < HF_DOF; ++r) {
        for (uint32_t s = 0; s < HF_DOF; ++s) {
            m->m[r][s] += w * c[r] * c[s];
        }
    }
}

/* Rebuild W^-1, T W^-1 T^T and the closed-form gain W^-1 T^T (T W^-1 T^T)^-1 (seed eq. 23)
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

static void to_norm(const hf_minpower_t *self, const hf_real_t tau[HF_DOF], hf_real_t tn[HF_DOF])
{
    tn[0] = tau[0] / self->f_ref;
    tn[1] = tau[1] / self->f_ref;
    tn[2] = tau[2] / (self->f_ref * self->l_ref);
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

static hf_real_t inf_norm3(const hf_real_t v[HF_DOF])
{
    return hf_max(hf_max(hf_fabs(v[0]), hf_fabs(v[1])), hf_fabs(v[2]));
}

static bool tau_finite(const hf_real_t tau[HF_DOF])
{
    return hf_isfinite(tau[0]) && hf_isfinite(tau[1]) && hf_isfinite(tau[2]);
}

/* ---- one allocation pass ---------------------------------------------------------------- */

/* Collect the free columns of the current modes and the effect of the fixed thrusters. */
static uint32_t build_cols(hf_minpower_t *self, hf_real_t tau_fix[HF_DOF])
{
    uint32_t k = 0;
    tau_fix[0] = tau_fix[1] = tau_fix[2] = HF_R(0.0);
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        const uint32_t j0 = self->T.thr_col[i];
        hf_real_t c[HF_DOF];
        switch (self->mode[i]) {
        case MODE_AXIAL:
            tcol(self, j0, self->cols[k].c);
            self->cols[k].winv = self->winv[i];
            self->cols[k].thr = (uint8_t)i;
            self->cols[k].slot = 0U;
            ++k;
            break;
        case MODE_AZ:
            for (uint32_t s = 0; s < 2U; ++s) {
                tcol(self, j0 + s, self->cols[k].c);
                self->cols[k].winv = self->winv[i];
                self->cols[k].thr = (uint8_t)i;
                self->cols[k].slot = (uint8_t)s;
                ++k;
            }
            break;
        case MODE_DIR:
        case MODE_ASTERN:
            angle_col(self, i, self->ang[i], self->cols[k].c);
            self->cols[k].winv = self->winv[i];
            self->cols[k].thr = (uint8_t)i;
            self->cols[k].slot = 0U;
            ++k;
            break;
        case MODE_FIXED:
            if (self->T.thr_ncol[i] == 1U) {
                tcol(self, j0, c);
                for (uint32_t r = 0; r < HF_DOF; ++r) {
                    tau_fix[r] += c[r] * self->fix[i][0];
                }
            } else {
                hf_real_t c2[HF_DOF];
                tcol(self, j0, c);
                tcol(self, j0 + 1U, c2);
                for (uint32_t r = 0; r < HF_DOF; ++r) {
                    tau_fix[r] += c[r] * self->fix[i][0] + c2[r] * self->fix[i][1];
                }
            }
            break;
        default:
            break;
        }
    }
    return k;
}

/* Minimum-power solution over the free columns for rhs (seed eq. 23 on the reduced problem):
 * y = (C W^-1 C^T)^-1 rhs, value_j = w_j^-1 c_j . y. Falls back to the pseudo-inverse when the
 * free columns lost rank (least squares, flagged by the residual check of the pass). */
static void solve_free(hf_minpower_t *self, uint32_t k, const hf_real_t rhs[HF_DOF])
{
    hf_mat3_t m = {{{HF_R(0.0), HF_R(0.0), HF_R(0.0)},
                    {HF_R(0.0), HF_R(0.0), HF_R(0.0)},
                    {HF_R(0.0), HF_R(0.0), HF_R(0.0)}}};
    hf_mat3_t l;
    hf_real_t y[HF_DOF];
    for (uint32_t q = 0; q < k; ++q) {
        add_outer(&m, self->cols[q].c, self->cols[q].winv);
    }
    if (hf_chol3_factor(&m, MP_CHOL_TOL, &l) == HF_OK) {
        hf_chol3_solve(&l, rhs, y);
    } else {
        hf_mat3_t p;
        (void)hf_sym3_pinv(&m, MP_EIG_TOL, &p);
        hf_mat3_vec(&p, rhs, y);
    }
    self->y_as[0] = y[0];
    self->y_as[1] = y[1];
    self->y_as[2] = y[2];
    for (uint32_t q = 0; q < k; ++q) {
        const hf_mp_col_t *cq = &self->cols[q];
        const hf_real_t v = cq->winv * (cq->c[0] * y[0] + cq->c[1] * y[1] + cq->c[2] * y[2]);
        self->val[cq->thr][cq->slot] = v;
    }
}

/* Body force (normalised) of thruster i in the current solution / fixed value. */
static void body_force(const hf_minpower_t *self, uint32_t i, hf_real_t *fx, hf_real_t *fy)
{
    *fx = HF_R(0.0);
    *fy = HF_R(0.0);
    switch (self->mode[i]) {
    case MODE_AXIAL:
        *fx = self->val[i][0];
        break;
    case MODE_AZ:
        *fx = self->val[i][0];
        *fy = self->val[i][1];
        break;
    case MODE_DIR:
    case MODE_ASTERN:
        *fx = self->val[i][0] * hf_cos(self->ang[i]);
        *fy = self->val[i][0] * hf_sin(self->ang[i]);
        break;
    case MODE_FIXED:
        *fx = self->fix[i][0];
        *fy = self->fix[i][1];
        break;
    default:
        break;
    }
}

/* Normalised f^T W f of the current pass state (axial thrusters: fx is the axial value). */
static hf_real_t pass_cost(const hf_minpower_t *self)
{
    hf_real_t cost = HF_R(0.0);
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        if (self->mode[i] == MODE_OFF) {
            continue;
        }
        hf_real_t fx;
        hf_real_t fy;
        body_force(self, i, &fx, &fy);
        cost += (fx * fx + fy * fy) / self->winv[i];
    }
    return cost;
}

/* Solve the current modes from scratch (used to compare rudder candidates). */
static hf_real_t solve_modes(hf_minpower_t *self, const hf_real_t tau_n[HF_DOF])
{
    hf_real_t tau_fix[HF_DOF];
    const uint32_t k = build_cols(self, tau_fix);
    if (k > 0U) {
        const hf_real_t rhs[HF_DOF] = {tau_n[0] - tau_fix[0], tau_n[1] - tau_fix[1],
                                       tau_n[2] - tau_fix[2]};
        solve_free(self, k, rhs);
    }
    return pass_cost(self);
}

/* Rudder procedure (seed section 4): the first main propeller whose virtual azimuth leaves its
 * rudder cone changes mode. Returns true when a mode changed (the caller re-solves). */
static bool rudder_step(hf_minpower_t *self, const hf_real_t tau_n[HF_DOF], uint32_t *flags)
{
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        if (self->mode[i] != MODE_AZ || self->type[i] != (uint8_t)HF_THR_MAIN_RUDDER) {
            continue;
        }
        const hf_real_t fx = self->val[i][0];
        const hf_real_t fy = self->val[i][1];
        const hf_real_t mag = hf_sqrt(fx * fx + fy * fy);
        if (mag <= MP_TINY) {
            continue;
        }
        const hf_real_t cd = hf_cos(self->dir[i]);
        const hf_real_t sd = hf_sin(self->dir[i]);
        const hf_real_t u = fx * cd + fy * sd;  /* along the shaft */
        const hf_real_t w = -fx * sd + fy * cd; /* across */
        const hf_real_t rel = hf_atan2(w, u);
        if (u >= HF_R(0.0) && rel >= self->amin[i] && rel <= self->amax[i]) {
            continue;
        }
        /* Nearest rudder limit (the cone lies within +-90 deg of the shaft). */
        const hf_real_t lim = rel > HF_R(0.0) ? self->amax[i] : self->amin[i];
        const hf_real_t a_lim = self->dir[i] + lim;
        if (u < HF_R(0.0)) {
            /* Astern half-plane. Astern thrust goes along the shaft only (-x): behind a
             * reversing propeller the rudder gives no useful side force. The FREE variant
             * also tries the clamped forward direction and keeps the cheaper one. */
            self->mode[i] = MODE_ASTERN;
            self->ang[i] = self->dir[i];
            if (self->cfg.rudder_mode == HF_MP_RUDDER_FREE) {
                const hf_real_t cost_astern = solve_modes(self, tau_n);
                self->mode[i] = MODE_DIR;
                self->ang[i] = a_lim;
                const hf_real_t cost_dir = solve_modes(self, tau_n);
                if (!(cost_dir < cost_astern)) {
                    self->mode[i] = MODE_ASTERN;
                    self->ang[i] = self->dir[i];
                } else {
                    *flags |= HF_MP_FLAG_RUDDER_LIMIT;
                }
            }
            return true;
        }
        *flags |= HF_MP_FLAG_RUDDER_LIMIT;
        if (self->cfg.rudder_mode == HF_MP_RUDDER_SEED) {
            /* Seed: set the angle to the closest limit, compute the virtual thruster's force
             * components there with the SAME magnitude (capped at the rating), remove them from
             * the problem and re-solve the reduced problem for the other thrusters. */
            const hf_real_t cap = hf_sqrt(self->winv[i]); /* max_fwd / f_ref */
            const hf_real_t fm = hf_min(mag, cap);
            self->mode[i] = MODE_FIXED;
            self->fix[i][0] = fm * hf_cos(a_lim);
            self->fix[i][1] = fm * hf_sin(a_lim);
        } else {
            /* Better variant: the direction is fixed, the magnitude stays a free variable. */
            self->mode[i] = MODE_DIR;
            self->ang[i] = a_lim;
        }
        return true;
    }
    return false;
}

/* Saturation: fix the worst violator at its limit. Returns true when one was fixed. */
static bool saturation_step(hf_minpower_t *self)
{
    int32_t worst = -1;
    hf_real_t worst_r = HF_R(1.0) + MP_SAT_TOL;
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        const uint8_t md = self->mode[i];
        if (md == MODE_OFF || md == MODE_FIXED) {
            continue;
        }
        const hf_real_t hi = hf_sqrt(self->winv[i]); /* max_fwd / f_ref */
        const hf_real_t lo = (md == MODE_DIR) ? HF_R(0.0) : self->max_rev[i] / self->f_ref;
        hf_real_t r;
        if (md == MODE_AZ) {
            const hf_real_t fx = self->val[i][0];
            const hf_real_t fy = self->val[i][1];
            r = hf_sqrt(fx * fx + fy * fy) / hi;
        } else {
            const hf_real_t v = self->val[i][0];
            if (v >= HF_R(0.0)) {
                r = v / hi;
            } else if (lo > HF_R(0.0)) {
                r = -v / lo;
            } else {
                r = HF_R(1.0) + MP_SAT_TOL + (-v / hi) + HF_R(1.0); /* no reverse at all */
            }
        }
        if (r > worst_r) {
            worst_r = r;
            worst = (int32_t)i;
        }
    }
    if (worst < 0) {
        return false;
    }
    const uint32_t i = (uint32_t)worst;
    const hf_real_t hi = hf_sqrt(self->winv[i]);
    switch (self->mode[i]) {
    case MODE_AXIAL: {
        const hf_real_t lo = -self->max_rev[i] / self->f_ref;
        self->fix[i][0] = hf_clamp(self->val[i][0], lo, hi);
        self->fix[i][1] = HF_R(0.0);
        break;
    }
    case MODE_AZ: {
        /* Keep the direction, scale the magnitude to the rating (redistributed inverse). */
        const hf_real_t s = HF_R(1.0) / worst_r; /* worst_r = |f| / max_fwd */
        self->fix[i][0] = self->val[i][0] * s;
        self->fix[i][1] = self->val[i][1] * s;
        break;
    }
    case MODE_DIR:
    case MODE_ASTERN: {
        const hf_real_t lo =
            (self->mode[i] == MODE_DIR) ? HF_R(0.0) : -self->max_rev[i] / self->f_ref;
        const hf_real_t v = hf_clamp(self->val[i][0], lo, hi);
        self->fix[i][0] = v * hf_cos(self->ang[i]);
        self->fix[i][1] = v * hf_sin(self->ang[i]);
        break;
    }
    default:
        break;
    }
    self->mode[i] = MODE_FIXED;
    return true;
}

/* Final guard: clamp every generalised thrust (SI) into its thruster's feasible set. The pass
 * normally satisfies the limits already; this only removes rounding excess and, if the
 * iteration bound was ever hit, a violation. */
static void enforce_limits(const hf_minpower_t *self, hf_real_t f[HF_MAX_GEN])
{
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        const uint32_t nc = self->T.thr_ncol[i];
        const uint32_t j = self->T.thr_col[i];
        if (nc == 0U) {
            continue;
        }
        if (((self->ready >> i) & 1U) == 0U) {
            f[j] = HF_R(0.0);
            if (nc == 2U) {
                f[j + 1U] = HF_R(0.0);
            }
            continue;
        }
        if (nc == 1U) {
            f[j] = hf_clamp(f[j], -self->max_rev[i], self->max_fwd[i]);
            continue;
        }
        hf_real_t fx = f[j];
        hf_real_t fy = f[j + 1U];
        if (!hf_isfinite(fx) || !hf_isfinite(fy)) {
            fx = HF_R(0.0);
            fy = HF_R(0.0);
        }
        if (self->type[i] == (uint8_t)HF_THR_MAIN_RUDDER) {
            const hf_real_t cd = hf_cos(self->dir[i]);
            const hf_real_t sd = hf_sin(self->dir[i]);
            hf_real_t u = fx * cd + fy * sd;
            hf_real_t w = -fx * sd + fy * cd;
            if (u < HF_R(0.0)) {
                u = hf_max(u, -self->max_rev[i]);
                w = HF_R(0.0);
            } else {
                const hf_real_t rel = hf_atan2(w, u);
                if (rel > self->amax[i] || rel < self->amin[i]) {
                    const hf_real_t mag = hf_sqrt(u * u + w * w);
                    const hf_real_t a = hf_clamp(rel, self->amin[i], self->amax[i]);
                    u = mag * hf_cos(a);
                    w = mag * hf_sin(a);
                }
            }
            fx = u * cd - w * sd;
            fy = u * sd + w * cd;
        }
        const hf_real_t mag = hf_sqrt(fx * fx + fy * fy);
        if (mag > self->max_fwd[i]) {
            const hf_real_t s = self->max_fwd[i] / mag;
            fx *= s;
            fy *= s;
        }
        f[j] = fx;
        f[j + 1U] = fy;
    }
}

/* T f (SI). */
static void apply_T(const hf_minpower_t *self, const hf_real_t f[HF_MAX_GEN], hf_real_t tau[HF_DOF])
{
    for (uint32_t r = 0; r < HF_DOF; ++r) {
        hf_real_t s = HF_R(0.0);
        for (uint32_t j = 0; j < self->T.m; ++j) {
            s += self->T.t[r][j] * f[j];
        }
        tau[r] = s;
    }
}

/* Compose the SI generalised thrusts of the pass state into pass_f (limits enforced) and
 * check T f = tau_n within MP_FEAS_TOL. */
static bool compose_and_check(hf_minpower_t *self, const hf_real_t tau_n[HF_DOF])
{
    for (uint32_t j = 0; j < self->T.m; ++j) {
        self->pass_f[j] = HF_R(0.0);
    }
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        if (self->mode[i] == MODE_OFF) {
            continue;
        }
        hf_real_t fx;
        hf_real_t fy;
        body_force(self, i, &fx, &fy);
        const uint32_t j = self->T.thr_col[i];
        self->pass_f[j] = fx * self->f_ref;
        if (self->T.thr_ncol[i] == 2U) {
            self->pass_f[j + 1U] = fy * self->f_ref;
        }
    }
    enforce_limits(self, self->pass_f);
    hf_real_t ach[HF_DOF];
    hf_real_t ach_n[HF_DOF];
    apply_T(self, self->pass_f, ach);
    to_norm(self, ach, ach_n);
    const hf_real_t res[HF_DOF] = {ach_n[0] - tau_n[0], ach_n[1] - tau_n[1], ach_n[2] - tau_n[2]};
    return inf_norm3(res) <= MP_FEAS_TOL * hf_max(HF_R(1.0), inf_norm3(tau_n));
}

/* ---- exact fallback: dual Newton ----------------------------------------------------------
 * The convex problem  min 1/2 sum |f_i|^2 / w_i  s.t.  T f = tau, f_i in C_i  (C_i: interval,
 * disc, or rudder cone intersected with the disc / the astern shaft interval for a main
 * propeller) has the concave dual  g(y) = y^T tau + sum_i min_{f in C_i} (1/2 |f|^2 / w_i -
 * y^T T_i f),  maximised over y in R^3. The inner minimiser is the projection onto C_i of the
 * unconstrained wish w_i T_i^T y (per-thruster weights are isotropic), grad g = tau - T f(y).
 * Semi-smooth Newton on the 3 dual variables with an Armijo line search: T f = tau to rounding
 * when tau is feasible, f inside the limits by construction; an infeasible tau leaves g
 * unbounded and the iteration ends unmet after HF_MP_NEWTON_ITER steps. */

/* Projection of p (2-D, shaft frame) onto the cone {amin <= angle <= amax} (|a| < 90 deg)
 * intersected with the disc of radius r; jl is the Jacobian of the projection (symmetric).
 * Inside test by cross-multiplication with tan of the limits (no atan2). */
static void proj_cone_disc(const hf_minpower_t *self, uint32_t i, hf_real_t *pu, hf_real_t *pw,
                           hf_real_t r, hf_real_t jl[2][2], bool *on_ray, hf_real_t *cone_mag)
{
    const hf_real_t p0 = *pu;
    const hf_real_t p1 = *pw;
    hf_real_t q0;
    hf_real_t q1;
    *on_ray = false;
    if (p0 > HF_R(0.0) && p1 <= p0 * self->tmax[i] && p1 >= p0 * self->tmin[i]) {
        q0 = p0;
        q1 = p1;
        jl[0][0] = jl[1][1] = HF_R(1.0);
        jl[0][1] = jl[1][0] = HF_R(0.0);
    } else {
        const hf_real_t *r1 = self->rlim[i][1];
        const hf_real_t *r2 = self->rlim[i][0];
        const hf_real_t d1 = p0 * r1[0] + p1 * r1[1];
        const hf_real_t d2 = p0 * r2[0] + p1 * r2[1];
        const hf_real_t *rr = d1 >= d2 ? r1 : r2;
        const hf_real_t d = hf_max(d1, d2);
        if (!(d > HF_R(0.0))) {
            q0 = q1 = HF_R(0.0);
            jl[0][0] = jl[0][1] = jl[1][0] = jl[1][1] = HF_R(0.0);
        } else {
            q0 = d * rr[0];
            q1 = d * rr[1];
            *on_ray = true;
            jl[0][0] = rr[0] * rr[0];
            jl[1][1] = rr[1] * rr[1];
            jl[0][1] = jl[1][0] = rr[0] * rr[1];
        }
    }
    /* Projection onto cone-and-disc = radial clip of the projection onto the cone. */
    const hf_real_t mag2 = q0 * q0 + q1 * q1;
    if (mag2 > r * r) {
        const hf_real_t mag = hf_sqrt(mag2);
        *cone_mag = mag;
        const hf_real_t sc = r / mag;
        if (*on_ray) {
            jl[0][0] = jl[0][1] = jl[1][0] = jl[1][1] = HF_R(0.0);
        } else {
            const hf_real_t u0 = q0 / mag;
            const hf_real_t u1 = q1 / mag;
            jl[0][0] = sc * (HF_R(1.0) - u0 * u0);
            jl[1][1] = sc * (HF_R(1.0) - u1 * u1);
            jl[0][1] = jl[1][0] = -sc * u0 * u1;
        }
        q0 *= sc;
        q1 *= sc;
    } else {
        *cone_mag = hf_sqrt(mag2);
    }
    *pu = q0;
    *pw = q1;
}

/* Result of one dual evaluation (hf_mp_dual_t, in the header for static sizing). */
typedef hf_mp_dual_t mp_dual_t;

/* Symmetric 3x3 accumulator in 6 entries: 00, 01, 02, 11, 12, 22. */
static void sym_add(hf_real_t s[6], const hf_real_t a[HF_DOF], const hf_real_t b[HF_DOF],
                    const hf_real_t cx[HF_DOF], const hf_real_t cy[HF_DOF])
{
    s[0] += a[0] * cx[0] + b[0] * cy[0];
    s[1] += a[0] * cx[1] + b[0] * cy[1];
    s[2] += a[0] * cx[2] + b[0] * cy[2];
    s[3] += a[1] * cx[1] + b[1] * cy[1];
    s[4] += a[1] * cx[2] + b[1] * cy[2];
    s[5] += a[2] * cx[2] + b[2] * cy[2];
}

/* f(y) into val/mode, T f, the Hessian and the dual value into *e.
 * A thruster whose wish w_i T_i^T y is inside its set contributes w_i T_i T_i^T (its part of
 * T W^-1 T^T, precomputed in mthr) to the Hessian, w_i T_i T_i^T y to T f and -1/2 y^T w_i T_i
 * T_i^T y to g; so only the thrusters at a limit are accumulated one by one (the rest is
 * mfull minus their parts). */
/* Modes of the dual solution (they depend only on the half-plane, not on y). */
static void dual_modes(hf_minpower_t *self, bool astern)
{
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        if (((self->ready >> i) & 1U) == 0U || self->T.thr_ncol[i] == 0U) {
            self->mode[i] = MODE_OFF;
        } else if (self->T.thr_ncol[i] == 1U) {
            self->mode[i] = MODE_AXIAL;
        } else if (astern && self->type[i] == (uint8_t)HF_THR_MAIN_RUDDER) {
            self->mode[i] = MODE_ASTERN;
            self->ang[i] = self->dir[i];
        } else {
            self->mode[i] = MODE_AZ;
        }
    }
}

static void dual_eval(hf_minpower_t *self, const hf_real_t y[HF_DOF], bool astern, mp_dual_t *e)
{
    hf_real_t mact[6] = {HF_R(0.0), HF_R(0.0), HF_R(0.0), HF_R(0.0), HF_R(0.0), HF_R(0.0)};
    hf_real_t hact[6] = {HF_R(0.0), HF_R(0.0), HF_R(0.0), HF_R(0.0), HF_R(0.0), HF_R(0.0)};
    hf_real_t tf0 = HF_R(0.0);
    hf_real_t tf1 = HF_R(0.0);
    hf_real_t tf2 = HF_R(0.0);
    hf_real_t g = HF_R(0.0);
    uint32_t nsat = 0;
    uint32_t nray = 0;
    const hf_real_t y0 = y[0]; /* locals: the stores into val must not force reloads */
    const hf_real_t y1 = y[1];
    const hf_real_t y2 = y[2];
    for (uint32_t k = 0; k < self->n_act; ++k) {
        const uint32_t i = self->act[k];
        const hf_real_t w = self->winv[i];
        const hf_real_t hi = self->hi_n[i];
        const bool main = self->type[i] == (uint8_t)HF_THR_MAIN_RUDDER;
        const uint32_t j = self->T.thr_col[i];
        const hf_real_t *mi = self->mthr[i];
        if (self->T.thr_ncol[i] == 1U || (main && astern)) {
            const hf_real_t *c;
            c = main ? self->cast[i] : self->coln[j];
            const hf_real_t lo = -self->lo_n[i];
            const hf_real_t v = c[0] * y0 + c[1] * y1 + c[2] * y2;
            const hf_real_t wish = w * v;
            const bool free = wish > lo && wish < hi;
            if (free && !main) {
                self->val[i][0] = wish;
                continue;
            }
            const hf_real_t f = free ? wish : hf_clamp(wish, lo, hi);
            nsat += !free && wish != HF_R(0.0);
            self->val[i][0] = f;
            for (uint32_t q = 0; q < 6U; ++q) {
                mact[q] += mi[q];
            }
            g += HF_R(0.5) * f * f * self->wi[i] - v * f;
            tf0 += c[0] * f;
            tf1 += c[1] * f;
            tf2 += c[2] * f;
            if (free) {
                const hf_real_t a[HF_DOF] = {w * c[0], w * c[1], w * c[2]};
                const hf_real_t z[HF_DOF] = {HF_R(0.0), HF_R(0.0), HF_R(0.0)};
                sym_add(hact, a, z, c, z);
            }
            continue;
        }
        const hf_real_t *cx = self->coln[j];
        const hf_real_t *cy = self->coln[j + 1U];
        const hf_real_t vx = cx[0] * y0 + cx[1] * y1 + cx[2] * y2;
        const hf_real_t vy = cy[0] * y0 + cy[1] * y1 + cy[2] * y2;
        hf_real_t f0 = w * vx;
        hf_real_t f1 = w * vy;
        hf_real_t j00;
        hf_real_t j01;
        hf_real_t j11;
        bool disc = true; /* the set is the disc here (azimuth, or main inside its cone) */
        if (main) {
            const hf_real_t cd = self->cdir[i];
            const hf_real_t sd = self->sdir[i];
            const hf_real_t p0 = f0 * cd + f1 * sd;
            const hf_real_t p1 = -f0 * sd + f1 * cd;
            disc = p0 > HF_R(0.0) && p1 <= p0 * self->tmax[i] && p1 >= p0 * self->tmin[i];
            if (!disc) {
                hf_real_t q0 = p0;
                hf_real_t q1 = p1;
                hf_real_t jl[2][2];
                bool on_ray;
                hf_real_t cmag;
                proj_cone_disc(self, i, &q0, &q1, hi, jl, &on_ray, &cmag);
                f0 = q0 * cd - q1 * sd;
                f1 = q0 * sd + q1 * cd;
                /* J = w R jl R^T, R = [[cd, -sd], [sd, cd]]. */
                const hf_real_t a00 = cd * jl[0][0] - sd * jl[1][0];
                const hf_real_t a01 = cd * jl[0][1] - sd * jl[1][1];
                const hf_real_t a10 = sd * jl[0][0] + cd * jl[1][0];
                const hf_real_t a11 = sd * jl[0][1] + cd * jl[1][1];
                j00 = w * (a00 * cd - a01 * sd);
                j01 = w * (a00 * sd + a01 * cd);
                j11 = w * (a10 * sd + a11 * cd);
                nray += on_ray;
                nsat += cmag > hi;
            }
        }
        if (disc) {
            /* Projection onto the disc (radial clip), its Jacobian in the body frame. */
            const hf_real_t mag2 = f0 * f0 + f1 * f1;
            if (mag2 <= w) { /* |f| <= hi, hi^2 = w */
                self->val[i][0] = f0;
                self->val[i][1] = f1;
                continue;
            }
            const hf_real_t inv = HF_R(1.0) / hf_sqrt(mag2);
            const hf_real_t sc = hi * inv;
            const hf_real_t u0 = f0 * inv;
            const hf_real_t u1 = f1 * inv;
            const hf_real_t ws = w * sc;
            j00 = ws * (HF_R(1.0) - u0 * u0);
            j11 = ws * (HF_R(1.0) - u1 * u1);
            j01 = -ws * u0 * u1;
            f0 *= sc;
            f1 *= sc;
            nsat += 1U;
        }
        self->val[i][0] = f0;
        self->val[i][1] = f1;
        for (uint32_t q = 0; q < 6U; ++q) {
            mact[q] += mi[q];
        }
        g += HF_R(0.5) * (f0 * f0 + f1 * f1) * self->wi[i] - vx * f0 - vy * f1;
        tf0 += cx[0] * f0 + cy[0] * f1;
        tf1 += cx[1] * f0 + cy[1] * f1;
        tf2 += cx[2] * f0 + cy[2] * f1;
        /* H_i = [cx cy] J [cx cy]^T: a = J00 cx + J01 cy, b = J01 cx + J11 cy. */
        const hf_real_t a[HF_DOF] = {j00 * cx[0] + j01 * cy[0], j00 * cx[1] + j01 * cy[1],
                                     j00 * cx[2] + j01 * cy[2]};
        const hf_real_t b[HF_DOF] = {j01 * cx[0] + j11 * cy[0], j01 * cx[1] + j11 * cy[1],
                                     j01 * cx[2] + j11 * cy[2]};
        sym_add(hact, a, b, cx, cy);
    }
    /* The free thrusters: M_free = T W^-1 T^T (ready) minus the accumulated parts. */
    const hf_mat3_t *mf = &self->mfull;
    const hf_real_t m00 = mf->m[0][0] - mact[0];
    const hf_real_t m01 = mf->m[0][1] - mact[1];
    const hf_real_t m02 = mf->m[0][2] - mact[2];
    const hf_real_t m11 = mf->m[1][1] - mact[3];
    const hf_real_t m12 = mf->m[1][2] - mact[4];
    const hf_real_t m22 = mf->m[2][2] - mact[5];
    const hf_real_t my0 = m00 * y0 + m01 * y1 + m02 * y2;
    const hf_real_t my1 = m01 * y0 + m11 * y1 + m12 * y2;
    const hf_real_t my2 = m02 * y0 + m12 * y1 + m22 * y2;
    e->tf[0] = tf0 + my0;
    e->tf[1] = tf1 + my1;
    e->tf[2] = tf2 + my2;
    e->h.m[0][0] = m00 + hact[0];
    e->h.m[0][1] = e->h.m[1][0] = m01 + hact[1];
    e->h.m[0][2] = e->h.m[2][0] = m02 + hact[2];
    e->h.m[1][1] = m11 + hact[3];
    e->h.m[1][2] = e->h.m[2][1] = m12 + hact[4];
    e->h.m[2][2] = m22 + hact[5];
    e->g = g - HF_R(0.5) * (y0 * my0 + y1 * my1 + y2 * my2) + y0 * self->dual_tau[0] +
           y1 * self->dual_tau[1] + y2 * self->dual_tau[2];
    e->nsat = nsat;
    e->nray = nray;
}

/* Support function of the feasible set in the direction T^T y: max over feasible f of y^T T f
 * (interval: max(v hi, v lo); disc: r |v|; cone and disc: r |P_cone(v)|). */
static hf_real_t dual_support(const hf_minpower_t *self, const hf_real_t y[HF_DOF], bool astern)
{
    hf_real_t sup = HF_R(0.0);
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        if (((self->ready >> i) & 1U) == 0U || self->T.thr_ncol[i] == 0U) {
            continue;
        }
        const hf_real_t hi = self->hi_n[i];
        const bool main = self->type[i] == (uint8_t)HF_THR_MAIN_RUDDER;
        const uint32_t j = self->T.thr_col[i];
        if (self->T.thr_ncol[i] == 1U || (main && astern)) {
            const hf_real_t *c = main ? self->cast[i] : self->coln[j];
            const hf_real_t v = c[0] * y[0] + c[1] * y[1] + c[2] * y[2];
            sup += hf_max(v * hi, -v * self->lo_n[i]);
            continue;
        }
        const hf_real_t *cx = self->coln[j];
        const hf_real_t *cy = self->coln[j + 1U];
        const hf_real_t vx = cx[0] * y[0] + cx[1] * y[1] + cx[2] * y[2];
        const hf_real_t vy = cy[0] * y[0] + cy[1] * y[1] + cy[2] * y[2];
        if (main) {
            hf_real_t p0 = vx * self->cdir[i] + vy * self->sdir[i];
            hf_real_t p1 = -vx * self->sdir[i] + vy * self->cdir[i];
            hf_real_t jl[2][2];
            bool on_ray;
            hf_real_t cmag;
            /* radius large enough not to clip: only the cone projection's length is used */
            proj_cone_disc(self, i, &p0, &p1, HF_R(2.0) * (hf_fabs(p0) + hf_fabs(p1)) + HF_R(1.0),
                           jl, &on_ray, &cmag);
            sup += hi * cmag;
        } else {
            sup += hi * hf_sqrt(vx * vx + vy * vy);
        }
    }
    return sup;
}

/* Solve H d = r for a symmetric 3x3 H by an unrolled Cholesky factorisation (the Newton
 * system; hf_chol3_factor/solve do the same with loops and a relative pivot test). False when
 * a pivot is not positive (or NaN). */
static bool solve3_spd(const hf_mat3_t *h, const hf_real_t r[HF_DOF], hf_real_t d[HF_DOF])
{
    const hf_real_t a00 = h->m[0][0];
    if (!(a00 > HF_R(0.0))) {
        return false;
    }
    const hf_real_t l00 = hf_sqrt(a00);
    const hf_real_t i0 = HF_R(1.0) / l00;
    const hf_real_t l10 = h->m[1][0] * i0;
    const hf_real_t l20 = h->m[2][0] * i0;
    const hf_real_t a11 = h->m[1][1] - l10 * l10;
    if (!(a11 > HF_R(0.0))) {
        return false;
    }
    const hf_real_t l11 = hf_sqrt(a11);
    const hf_real_t i1 = HF_R(1.0) / l11;
    const hf_real_t l21 = (h->m[2][1] - l20 * l10) * i1;
    const hf_real_t a22 = h->m[2][2] - l20 * l20 - l21 * l21;
    if (!(a22 > HF_R(0.0))) {
        return false;
    }
    const hf_real_t i2 = HF_R(1.0) / hf_sqrt(a22);
    const hf_real_t z0 = r[0] * i0;
    const hf_real_t z1 = (r[1] - l10 * z0) * i1;
    const hf_real_t z2 = (r[2] - l20 * z0 - l21 * z1) * i2;
    const hf_real_t x2 = z2 * i2;
    const hf_real_t x1 = (z1 - l21 * x2) * i1;
    d[0] = (z0 - l10 * x1 - l20 * x2) * i0;
    d[1] = x1;
    d[2] = x2;
    return true;
}

/* Semi-smooth Newton on the dual from y_start. On success (T f = tau_n within a quarter of
 * MP_FEAS_TOL) val/mode hold f(y) and the SATURATED / RUDDER_LIMIT bits of the result are
 * OR-ed into *flags. Every iteration is one evaluation when the full step is accepted (the
 * trial point's evaluation, Hessian included, becomes the next iterate's). */
static bool dual_newton(hf_minpower_t *self, const hf_real_t tau_n[HF_DOF], bool astern,
                        const hf_real_t y_start[HF_DOF], uint32_t *flags, uint32_t *iters)
{
    hf_real_t y[HF_DOF] = {y_start[0], y_start[1], y_start[2]};
    mp_dual_t *cur = &self->dual_buf[0];
    mp_dual_t *trial = &self->dual_buf[1];
    dual_modes(self, astern);
    self->dual_tau[0] = tau_n[0];
    self->dual_tau[1] = tau_n[1];
    self->dual_tau[2] = tau_n[2];
    const hf_real_t tn_norm = hf_max(HF_R(1.0), inf_norm3(tau_n));
    const hf_real_t tol = HF_R(0.25) * MP_FEAS_TOL * tn_norm;
    hf_real_t r_prev = HF_R(0.0);
    dual_eval(self, y, astern, cur);
    for (uint32_t it = 0; it < HF_MP_NEWTON_ITER; ++it) {
        ++*iters;
        const hf_real_t r[HF_DOF] = {tau_n[0] - cur->tf[0], tau_n[1] - cur->tf[1],
                                     tau_n[2] - cur->tf[2]};
        const hf_real_t rn = inf_norm3(r);
        if (rn <= tol) {
            *flags |= (cur->nsat > 0U ? HF_MP_FLAG_SATURATED : 0U) |
                      (cur->nray > 0U ? HF_MP_FLAG_RUDDER_LIMIT : 0U);
            return true;
        }
        /* Separation certificate: y^T tau > max over the feasible set of y^T T f proves tau
         * infeasible (for this main-propeller half-plane); stop early. Evaluated only when the
         * residual did not drop tenfold in the last step (no quadratic convergence: likely
         * infeasible), which saves its cost on the common feasible solve. */
        if (it > 0U && rn > HF_R(0.1) * r_prev) {
            const hf_real_t ytau = y[0] * tau_n[0] + y[1] * tau_n[1] + y[2] * tau_n[2];
            const hf_real_t ynorm = hf_fabs(y[0]) + hf_fabs(y[1]) + hf_fabs(y[2]);
            if (ytau - dual_support(self, y, astern) > MP_SEP_TOL * ynorm * tn_norm) {
                return false;
            }
        }
        r_prev = rn;
        /* Levenberg term keeps the step defined when every thruster is at a limit. */
        hf_mat3_t *h = &cur->h; /* not needed after this step: modified in place */
        const hf_real_t tr = h->m[0][0] + h->m[1][1] + h->m[2][2];
        const hf_real_t mu = MP_NEWTON_MU * (tr > HF_R(0.0) ? tr : HF_R(1.0));
        for (uint32_t k = 0; k < HF_DOF; ++k) {
            h->m[k][k] += mu;
        }
        hf_real_t d[HF_DOF];
        if (!solve3_spd(h, r, d)) {
            return false;
        }
        const hf_real_t slope = r[0] * d[0] + r[1] * d[1] + r[2] * d[2];
        hf_real_t t = HF_R(1.0);
        bool accepted = false;
        for (uint32_t ls = 0; ls < MP_NEWTON_LS; ++ls) {
            const hf_real_t yt[HF_DOF] = {y[0] + t * d[0], y[1] + t * d[1], y[2] + t * d[2]};
            dual_eval(self, yt, astern, trial);
            /* Armijo on the dual value; near the optimum the increase (~ |r|^2) is below the
             * rounding of g, so a step that halves the residual is accepted as well, provided g
             * did not drop by more than its rounding (else the iteration can cycle). */
            bool ok = trial->g >= cur->g + HF_R(1e-4) * t * slope;
            if (!ok && trial->g >= cur->g - MP_G_TOL * (HF_R(1.0) + hf_fabs(cur->g))) {
                const hf_real_t rt[HF_DOF] = {tau_n[0] - trial->tf[0], tau_n[1] - trial->tf[1],
                                              tau_n[2] - trial->tf[2]};
                ok = inf_norm3(rt) <= HF_R(0.5) * rn;
            }
            if (ok) {
                y[0] = yt[0];
                y[1] = yt[1];
                y[2] = yt[2];
                mp_dual_t *tmp = cur;
                cur = trial;
                trial = tmp;
                accepted = true;
                break;
            }
            t *= HF_R(0.5);
        }
        if (!accepted) {
            break;
        }
    }
    return false;
}

/* Shaft-frame sign of a main propeller's thrust in an SI result: true when it pushes astern. */
static bool main_astern(const hf_minpower_t *self, const hf_real_t f[HF_MAX_GEN])
{
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        if (self->type[i] == (uint8_t)HF_THR_MAIN_RUDDER && ((self->ready >> i) & 1U) != 0U) {
            const uint32_t j = self->T.thr_col[i];
            if (f[j] * self->cdir[i] + f[j + 1U] * self->sdir[i] < HF_R(0.0)) {
                return true;
            }
        }
    }
    return false;
}

/* The active-set pass met tau with a thrust or rudder limit active. Fixing a thruster at its
 * limit in a fixed direction (azimuth scaled back along its wish, main propeller on a ray) is
 * feasible but not optimal: the optimum lets it slide along its circle, and a fixed thruster is
 * never released. Finish with the exact convex solver (dual Newton, the same problem in the
 * main propeller's half-plane of the pass) warm-started from the pass's multiplier; keep the
 * cheaper of the two (the Newton result, unless rounding says otherwise). pass_f holds the
 * result either way. */
static void polish(hf_minpower_t *self, const hf_real_t tau_n[HF_DOF], uint32_t *flags,
                   uint32_t *iters)
{
    const hf_real_t cost_as = hf_minpower_cost(self, self->pass_f);
    const bool astern = main_astern(self, self->pass_f);
    copy_f(self->save_f, self->pass_f, self->T.m);
    uint32_t nf = 0;
    if (dual_newton(self, tau_n, astern, self->y_as, &nf, iters) &&
        compose_and_check(self, tau_n) && hf_minpower_cost(self, self->pass_f) <= cost_as) {
        *flags = (*flags & ~(HF_MP_FLAG_SATURATED | HF_MP_FLAG_RUDDER_LIMIT)) | nf;
        return;
    }
    copy_f(self->pass_f, self->save_f, self->T.m);
}

/* One allocation pass for the normalised demand tau_n: closed form, then the rudder procedure
 * and the saturation loop (fix the worst violator at its limit, re-solve the rest). Writes the
 * SI result to pass_f. Returns true when T f = tau_n within MP_FEAS_TOL. */
static bool run_pass(hf_minpower_t *self, const hf_real_t tau_n[HF_DOF], uint32_t *flags,
                     uint32_t *iters)
{
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        self->fix[i][0] = self->fix[i][1] = HF_R(0.0);
        self->val[i][0] = self->val[i][1] = HF_R(0.0);
        self->ang[i] = self->dir[i];
        if (((self->ready >> i) & 1U) == 0U || self->T.thr_ncol[i] == 0U) {
            self->mode[i] = MODE_OFF;
        } else {
            self->mode[i] = self->T.thr_ncol[i] == 1U ? MODE_AXIAL : MODE_AZ;
        }
    }
    for (uint32_t it = 0; it < HF_MP_MAX_ITER; ++it) {
        ++*iters;
        if (it == 0U) {
            /* Nothing is active yet: the precomputed closed form, 3 m multiply-adds. */
            hf_mat3_vec(&self->minv, tau_n, self->y_as);
            for (uint32_t j = 0; j < self->T.m; ++j) {
                const uint32_t i = self->T.col_thr[j];
                const uint32_t s = j - self->T.thr_col[i];
                self->val[i][s] = self->pinv[j][0] * tau_n[0] + self->pinv[j][1] * tau_n[1] +
                                  self->pinv[j][2] * tau_n[2];
            }
        } else {
            hf_real_t tau_fix[HF_DOF];
            const uint32_t k = build_cols(self, tau_fix);
            if (k == 0U) {
                break; /* everything fixed: the residual check below decides */
            }
            const hf_real_t rhs[HF_DOF] = {tau_n[0] - tau_fix[0], tau_n[1] - tau_fix[1],
                                           tau_n[2] - tau_fix[2]};
            solve_free(self, k, rhs);
        }
        if (rudder_step(self, tau_n, flags)) {
            continue;
        }
        if (saturation_step(self)) {
            *flags |= HF_MP_FLAG_SATURATED;
            continue;
        }
        break;
    }
    if (compose_and_check(self, tau_n)) {
        if (self->cfg.rudder_mode == HF_MP_RUDDER_FREE &&
            (*flags & (HF_MP_FLAG_SATURATED | HF_MP_FLAG_RUDDER_LIMIT)) != 0U) {
            polish(self, tau_n, flags, iters);
        }
        return true;
    }
    /* The active-set heuristic did not meet tau. Before calling it infeasible, solve the convex
     * problem exactly (dual Newton) with each main propeller in the half-plane the heuristic
     * ended in, then in the other one. */
    bool astern = false;
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        if (self->type[i] == (uint8_t)HF_THR_MAIN_RUDDER && self->mode[i] == MODE_ASTERN) {
            astern = true;
        }
    }
    for (uint32_t attempt = 0; attempt < 2U; ++attempt) {
        const bool a = attempt == 0U ? astern : !astern;
        hf_real_t y0[HF_DOF];
        hf_mat3_vec(&self->minv, tau_n, y0); /* the unconstrained multiplier */
        if (dual_newton(self, tau_n, a, y0, flags, iters) && compose_and_check(self, tau_n)) {
            return true;
        }
        if (!self->has_main) {
            break;
        }
    }
    return false;
}

/* ---- fast paths ----------------------------------------------------------------------------
 * Taken when the factors are current and the ready set has full rank (FREE rudder mode for the
 * rudder and exact paths). Each either writes the complete output and returns true, or returns
 * false and leaves the output to the general path. */

/* Limits of thruster i on the normalised generalised thrusts v (its columns), without sqrt or
 * atan2: tunnel/fixed -lo <= v <= hi; azimuth |f|^2 <= hi^2; main propeller |f|^2 <= hi^2 and
 * inside the rudder cone (u >= 0, u tan(min) <= w <= u tan(max), shaft frame). */
static bool within(const hf_minpower_t *self, uint32_t i, const hf_real_t *v)
{
    if (self->T.thr_ncol[i] == 1U) {
        return v[0] <= self->hi_n[i] && v[0] >= -self->lo_n[i];
    }
    if (v[0] * v[0] + v[1] * v[1] > self->winv[i]) {
        return false;
    }
    if (self->type[i] != (uint8_t)HF_THR_MAIN_RUDDER) {
        return true;
    }
    const hf_real_t u = v[0] * self->cdir[i] + v[1] * self->sdir[i];
    const hf_real_t w = -v[0] * self->sdir[i] + v[1] * self->cdir[i];
    return u >= HF_R(0.0) && w <= u * self->tmax[i] && w >= u * self->tmin[i];
}

/* Write the output from fv (normalised) with the given flags; cost = sum fv_j^2 / winv. */
static void fast_output(hf_minpower_t *self, uint32_t flags, uint32_t iters,
                        hf_minpower_output_t *out)
{
    const hf_real_t fr = self->f_ref;
    hf_real_t cost = HF_R(0.0);
    for (uint32_t j = 0; j < self->T.m; ++j) {
        const hf_real_t v = self->fv[j];
        out->f[j] = v * fr;
        cost += v * v * self->wc[j];
    }
    out->cost = cost;
    out->flags = flags;
    out->iterations = iters;
    out->passes = 1;
}

/* Rudder-only limit (FREE mode): main propeller i left its cone in the closed form and every
 * other thruster is inside its limits. Replacing its two columns by one axial column at body
 * angle a keeps T W^-1 T^T except for the direction across the ray, b = (-sin a, cos a) in
 * (fx, fy): M' = M - w c_b c_b^T, a rank-one downdate, so (Sherman-Morrison)
 *     y' = y0 + s M^-1 c_b,   s = w (c_b . y0) / (1 - w c_b . M^-1 c_b),   y0 = M^-1 tau,
 * and f_j = w_j c_j . y' (seed eq. 23 on the modified problem). A ray solution is optimal when
 * the thrust along it is >= 0 and the multiplier of "nothing across the ray", w c_b . y', points
 * out of the cone (the wish lies beyond that limit). In the astern half-plane the shaft axis is
 * the other candidate (astern along -x only) and the cheaper one is kept, as in the general
 * path. Writes fv and returns the cost, or a negative value when M' is singular. */
static hf_real_t ray_solve(hf_minpower_t *self, uint32_t i, hf_real_t ray0, hf_real_t ray1,
                           const hf_real_t y0[HF_DOF], hf_real_t *val, hf_real_t *cross,
                           uint32_t *nviol)
{
    const uint32_t jm = self->T.thr_col[i];
    const hf_real_t *cx = self->coln[jm];
    const hf_real_t *cy = self->coln[jm + 1U];
    const hf_real_t w = self->winv[i];
    const hf_real_t cb[HF_DOF] = {-ray1 * cx[0] + ray0 * cy[0], -ray1 * cx[1] + ray0 * cy[1],
                                  -ray1 * cx[2] + ray0 * cy[2]};
    hf_real_t u[HF_DOF];
    hf_mat3_vec(&self->minv, cb, u);
    const hf_real_t den = HF_R(1.0) - w * (cb[0] * u[0] + cb[1] * u[1] + cb[2] * u[2]);
    *nviol = 0;
    if (!(den > MP_CHOL_TOL)) {
        return HF_R(-1.0);
    }
    const hf_real_t s = w * (cb[0] * y0[0] + cb[1] * y0[1] + cb[2] * y0[2]) / den;
    const hf_real_t y[HF_DOF] = {y0[0] + s * u[0], y0[1] + s * u[1], y0[2] + s * u[2]};
    const hf_real_t y0n = y[0];
    const hf_real_t y1n = y[1];
    const hf_real_t y2n = y[2];
    hf_real_t cost = HF_R(0.0);
    uint32_t nv = 0;
    for (uint32_t k = 0; k < self->n_act; ++k) {
        const uint32_t t = self->act[k];
        const uint32_t j = self->T.thr_col[t];
        const hf_real_t wt = self->winv[t];
        const hf_real_t *c0 = self->coln[j];
        const hf_real_t v0 = wt * (c0[0] * y0n + c0[1] * y1n + c0[2] * y2n);
        self->fv[j] = v0;
        if (self->T.thr_ncol[t] == 1U) {
            cost += v0 * v0 * self->wi[t];
            nv += !(v0 <= self->hi_n[t] && v0 >= -self->lo_n[t]);
            continue;
        }
        const hf_real_t *c1 = self->coln[j + 1U];
        const hf_real_t v1 = wt * (c1[0] * y0n + c1[1] * y1n + c1[2] * y2n);
        self->fv[j + 1U] = v1;
        if (t == i) {
            /* Main propeller: thrust along the ray (v0, v1 are its wish). */
            *val = v0 * ray0 + v1 * ray1;
            *cross = -v0 * ray1 + v1 * ray0;
            self->fv[j] = *val * ray0;
            self->fv[j + 1U] = *val * ray1;
            cost += *val * *val * self->wi[t];
            continue;
        }
        cost += (v0 * v0 + v1 * v1) * self->wi[t];
        nv += !within(self, t, &self->fv[j]);
    }
    *nviol = nv;
    return cost;
}

static bool fast_rudder(hf_minpower_t *self, const hf_real_t tau[HF_DOF],
                        const hf_real_t tn[HF_DOF], uint32_t i, hf_minpower_output_t *out)
{
    const uint32_t jm = self->T.thr_col[i];
    const hf_real_t *px = self->pinv[jm];
    const hf_real_t *py = self->pinv[jm + 1U];
    const hf_real_t fx = px[0] * tn[0] + px[1] * tn[1] + px[2] * tn[2];
    const hf_real_t fy = py[0] * tn[0] + py[1] * tn[1] + py[2] * tn[2];
    const hf_real_t u = fx * self->cdir[i] + fy * self->sdir[i];
    const hf_real_t w = -fx * self->sdir[i] + fy * self->cdir[i];
    if (u * u + w * w <= MP_TINY * MP_TINY ||
        (u >= HF_R(0.0) && w <= u * self->tmax[i] && w >= u * self->tmin[i])) {
        return false; /* tiny, or only the magnitude is over: not a rudder case */
    }
    /* Nearest rudder limit: the side of the cone the wish is on. */
    const uint32_t side = (u >= HF_R(0.0) ? w > u * self->tmax[i] : w > HF_R(0.0)) ? 1U : 0U;
    hf_real_t y0[HF_DOF];
    hf_mat3_vec(&self->minv, tn, y0);
    hf_real_t val = HF_R(0.0); /* ray_solve leaves them unset when it returns a negative cost */
    hf_real_t cross = HF_R(0.0);
    bool astern = false;
    uint32_t nv = 0;
    hf_real_t cost =
        ray_solve(self, i, self->blim[i][side][0], self->blim[i][side][1], y0, &val, &cross, &nv);
    if (u < HF_R(0.0)) {
        /* Astern half-plane: also the shaft axis; keep the cheaper (ties go astern). */
        hf_real_t val_a = HF_R(0.0);
        hf_real_t cross_a = HF_R(0.0);
        uint32_t nv_a = 0;
        const hf_real_t cost_a =
            ray_solve(self, i, self->cdir[i], self->sdir[i], y0, &val_a, &cross_a, &nv_a);
        if (cost_a < HF_R(0.0)) {
            return false;
        }
        if (!(cost < cost_a)) {
            astern = true;
            cost = cost_a;
            val = val_a;
            nv = nv_a;
        } else {
            cost = ray_solve(self, i, self->blim[i][side][0], self->blim[i][side][1], y0, &val,
                             &cross, &nv);
        }
    }
    if (cost < HF_R(0.0)) {
        return false;
    }
    if (nv != 0U) {
        return false;
    }
    if (astern) {
        if (!(val <= self->hi_n[i] && val >= -self->lo_n[i])) {
            return false;
        }
    } else if (!(val >= HF_R(0.0) && val <= self->hi_n[i] &&
                 (side == 1U ? cross >= HF_R(0.0) : cross <= HF_R(0.0)))) {
        return false;
    }
    uint32_t flags = astern ? 0U : HF_MP_FLAG_RUDDER_LIMIT;
    if (astern && val < HF_R(0.0)) {
        flags |= HF_MP_FLAG_ASTERN;
    }
    fast_output(self, flags, 2U, out);
    apply_T(self, out->f, out->tau_achieved);
    (void)tau;
    if (!astern) {
        self->err.rudder_limited++;
    }
    return true;
}

/* Closed form with no active limit (the common tick): f = pinv tau (3 m multiply-adds), every
 * thruster checked without sqrt/atan2. T f = tau holds to rounding for this solution (the gain
 * is a right inverse of T at full rank), so tau_achieved is the demand itself. Falls to the
 * rudder update when only a main propeller's rudder limit is violated. */
static bool fast_step(hf_minpower_t *self, const hf_real_t tau[HF_DOF], const hf_real_t tn[HF_DOF],
                      hf_minpower_output_t *out)
{
    /* One loop over the ready thrusters (list built by refactor): their columns of the
     * closed form, the limit check and the cost. Failed columns stay zero in fv. */
    const hf_real_t t0 = tn[0];
    const hf_real_t t1 = tn[1];
    const hf_real_t t2 = tn[2];
    const hf_real_t fr = self->f_ref;
    uint32_t nv = 0;
    uint32_t last = 0;
    hf_real_t cost = HF_R(0.0);
    hf_real_t *restrict fo = out->f;
    for (uint32_t k = 0; k < self->n_act; ++k) {
        const uint32_t i = self->act[k];
        const uint32_t j = self->T.thr_col[i];
        const hf_real_t *p0 = self->pinv[j];
        const hf_real_t v0 = p0[0] * t0 + p0[1] * t1 + p0[2] * t2;
        fo[j] = v0 * fr;
        bool ok;
        hf_real_t q;
        if (self->T.thr_ncol[i] == 1U) {
            ok = v0 <= self->hi_n[i] && v0 >= -self->lo_n[i];
            q = v0 * v0;
        } else {
            const hf_real_t *p1 = self->pinv[j + 1U];
            const hf_real_t v1 = p1[0] * t0 + p1[1] * t1 + p1[2] * t2;
            fo[j + 1U] = v1 * fr;
            q = v0 * v0 + v1 * v1;
            ok = q <= self->winv[i];
            if (self->type[i] == (uint8_t)HF_THR_MAIN_RUDDER) {
                const hf_real_t u = v0 * self->cdir[i] + v1 * self->sdir[i];
                const hf_real_t w = -v0 * self->sdir[i] + v1 * self->cdir[i];
                ok = ok && u >= HF_R(0.0) && w <= u * self->tmax[i] && w >= u * self->tmin[i];
            }
        }
        cost += q * self->wi[i];
        if (!ok) {
            ++nv;
            last = i;
        }
    }
    if (nv == 0U) {
        if (self->n_act != self->n_cols_thr) { /* failed thrusters: their columns are zero */
            for (uint32_t j = 0; j < self->T.m; ++j) {
                if (((self->ready >> self->T.col_thr[j]) & 1U) == 0U) {
                    fo[j] = HF_R(0.0);
                }
            }
        }
        out->cost = cost;
        out->flags = 0U;
        out->iterations = 1U;
        out->passes = 1U;
        out->tau_achieved[0] = tau[0];
        out->tau_achieved[1] = tau[1];
        out->tau_achieved[2] = tau[2];
        return true;
    }
    if (nv == 1U && self->type[last] == (uint8_t)HF_THR_MAIN_RUDDER &&
        self->cfg.rudder_mode == HF_MP_RUDDER_FREE) {
        return fast_rudder(self, tau, tn, last, out);
    }
    return false;
}

/* Any other active limit (FREE mode, main propellers ahead in the closed form): the exact
 * convex solver (dual Newton) from the unconstrained multiplier, in the forward half-plane, as
 * the general path would end after its active-set pass and polish. False (general path) when it
 * does not meet tau: infeasible demands, or astern needed. */
static bool fast_exact(hf_minpower_t *self, const hf_real_t tn[HF_DOF], hf_minpower_output_t *out)
{
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        if (self->type[i] == (uint8_t)HF_THR_MAIN_RUDDER && ((self->ready >> i) & 1U) != 0U) {
            const uint32_t j = self->T.thr_col[i];
            const hf_real_t *px = self->pinv[j];
            const hf_real_t *py = self->pinv[j + 1U];
            const hf_real_t fx = px[0] * tn[0] + px[1] * tn[1] + px[2] * tn[2];
            const hf_real_t fy = py[0] * tn[0] + py[1] * tn[1] + py[2] * tn[2];
            if (fx * self->cdir[i] + fy * self->sdir[i] < HF_R(0.0)) {
                return false; /* astern wanted: the general path compares both half-planes */
            }
        }
    }
    hf_real_t y0[HF_DOF];
    hf_mat3_vec(&self->minv, tn, y0);
    uint32_t flags = 0;
    uint32_t iters = 0;
    if (!dual_newton(self, tn, false, y0, &flags, &iters)) {
        return false;
    }
    /* val holds the projections onto each thruster's set (forward half-plane), so T f = tau
     * within the Newton tolerance and every limit holds up to rounding; the guard below
     * removes that rounding (no sqrt or atan2 unless a value is over). */
    const hf_real_t fr = self->f_ref;
    hf_real_t cost = HF_R(0.0);
    if (self->n_act != self->n_cols_thr) {
        for (uint32_t j = 0; j < self->T.m; ++j) {
            out->f[j] = HF_R(0.0);
        }
    }
    for (uint32_t k = 0; k < self->n_act; ++k) {
        const uint32_t i = self->act[k];
        const uint32_t j = self->T.thr_col[i];
        if (self->T.thr_ncol[i] == 1U) {
            const hf_real_t v = hf_clamp(self->val[i][0], -self->lo_n[i], self->hi_n[i]);
            out->f[j] = v * fr;
            cost += v * v * self->wi[i];
            continue;
        }
        hf_real_t f0 = self->val[i][0];
        hf_real_t f1 = self->val[i][1];
        if (self->type[i] == (uint8_t)HF_THR_MAIN_RUDDER) {
            const hf_real_t u = f0 * self->cdir[i] + f1 * self->sdir[i];
            const hf_real_t w = -f0 * self->sdir[i] + f1 * self->cdir[i];
            if (!(u >= HF_R(0.0) && w <= u * self->tmax[i] && w >= u * self->tmin[i])) {
                const hf_real_t *ray = self->blim[i][w > HF_R(0.0) ? 1U : 0U];
                const hf_real_t d = hf_max(HF_R(0.0), f0 * ray[0] + f1 * ray[1]);
                f0 = d * ray[0];
                f1 = d * ray[1];
            }
        }
        const hf_real_t m2 = f0 * f0 + f1 * f1;
        if (m2 > self->winv[i]) {
            const hf_real_t sc = self->hi_n[i] / hf_sqrt(m2);
            f0 *= sc;
            f1 *= sc;
        }
        out->f[j] = f0 * fr;
        out->f[j + 1U] = f1 * fr;
        cost += (f0 * f0 + f1 * f1) * self->wi[i];
    }
    out->flags = flags;
    out->iterations = iters;
    out->passes = 1;
    out->cost = cost;
    apply_T(self, out->f, out->tau_achieved);
    if ((flags & HF_MP_FLAG_SATURATED) != 0U) {
        self->err.saturated++;
    }
    if ((flags & HF_MP_FLAG_RUDDER_LIMIT) != 0U) {
        self->err.rudder_limited++;
    }
    return true;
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

static void copy_f(hf_real_t dst[HF_MAX_GEN], const hf_real_t src[HF_MAX_GEN], uint32_t m)
{
    for (uint32_t j = 0; j < m; ++j) {
        dst[j] = src[j];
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
    for (uint32_t j = 0; j < self->T.m; ++j) {
        const hf_real_t q = f[j] / self->max_fwd[self->T.col_thr[j]];
        cost += q * q;
    }
    return cost;
}

void hf_minpower_solve_eq(hf_minpower_t *self, const hf_real_t tau[HF_DOF], hf_mask_t ready_mask,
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

void hf_minpower_step(hf_minpower_t *self, const hf_real_t tau[HF_DOF], hf_mask_t ready_mask,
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
    if (tau == NULL || !tau_finite(tau)) {
        zero_out(self, out);
        out->flags = HF_MP_FLAG_BAD_INPUT;
        self->err.bad_input++;
        return;
    }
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
        if (fast_step(self, tau, tn, out)) {
            return;
        }
        if (self->cfg.rudder_mode == HF_MP_RUDDER_FREE && fast_exact(self, tn, out)) {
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
    bool ok = run_pass(self, target, &pflags, &out->iterations);
    uint32_t best_flags = pflags;
    copy_f(self->best_f, self->pass_f, self->T.m);
    if (!ok) {
        /* Infeasible: the axes yield in reverse priority order. Find the first axis (from the
         * lowest priority) whose removal makes the rest feasible, then bisect on its scale.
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
        const uint32_t n_axes = self->rank < HF_DOF ? 1U : HF_DOF;
        for (uint32_t kr = 0; kr < n_axes && !done; ++kr) {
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
            if (!run_pass(self, base, &pflags, &out->iterations)) {
                t[a] = HF_R(0.0); /* even without this axis: yield it entirely, go on */
                continue;
            }
            copy_f(self->best_f, self->pass_f, self->T.m);
            best_flags = pflags;
            hf_real_t lo = HF_R(0.0);
            hf_real_t hi = HF_R(1.0);
            for (uint32_t b = 0; b < HF_MP_BISECT; ++b) {
                const hf_real_t mid = HF_R(0.5) * (lo + hi);
                hf_real_t tm[HF_DOF];
                for (uint32_t r = 0; r < HF_DOF; ++r) {
                    tm[r] = base[r] + scale_of[r] * mid * t[r];
                }
                pflags = 0;
                out->passes++;
                if (run_pass(self, tm, &pflags, &out->iterations)) {
                    lo = mid;
                    copy_f(self->best_f, self->pass_f, self->T.m);
                    best_flags = pflags;
                } else {
                    hi = mid;
                }
            }
            done = true;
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
    out->flags = flags;
    apply_T(self, out->f, out->tau_achieved);
    out->cost = hf_minpower_cost(self, out->f);
}
