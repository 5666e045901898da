/// @file hf_minpower_active.c
/// Minimum-power allocation ([DP-tanker] eq. 19-25): the general active-set pass (closed form, the
/// [DP-tanker] section 4 rudder procedure, the saturation loop), finished by the exact dual solver.
/// See hf_minpower_internal.h for how the solver files fit together, docs/minpower.md for the
/// method.
#include "hf_minpower_internal.h"

/* Collect the free columns of the current modes and the effect of the fixed thrusters. */
static uint32_t build_cols(hf_minpower_t *self, hf_real_t tau_fix[HF_DOF])
{
    uint32_t k = 0;
    tau_fix[0] = tau_fix[1] = tau_fix[2] = HF_R(0.0);
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        const uint32_t j0 = self->T.thr_col[i];
        hf_real_t c[HF_DOF];
        switch (self->mode[i]) {
        case MP_MODE_AXIAL:
            tcol(self, j0, self->cols[k].c);
            self->cols[k].winv = self->winv[i];
            self->cols[k].thr = (uint8_t)i;
            self->cols[k].slot = 0U;
            ++k;
            break;
        case MP_MODE_AZ:
            for (uint32_t s = 0; s < 2U; ++s) {
                tcol(self, j0 + s, self->cols[k].c);
                self->cols[k].winv = self->winv[i];
                self->cols[k].thr = (uint8_t)i;
                self->cols[k].slot = (uint8_t)s;
                ++k;
            }
            break;
        case MP_MODE_DIR:
        case MP_MODE_ASTERN:
            angle_col(self, i, self->ang[i], self->cols[k].c);
            self->cols[k].winv = self->winv[i];
            self->cols[k].thr = (uint8_t)i;
            self->cols[k].slot = 0U;
            ++k;
            break;
        case MP_MODE_FIXED:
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

/* Orthonormal basis e[0..r) of the span of the free columns (= the range of M = C W^-1 C^T):
 * greedy modified Gram-Schmidt, each round taking the column with the largest weighted residual
 * w_q^-1 |c_q - projection|^2 and stopping when it is below MP_EIG_TOL of the largest weighted
 * column norm (the pseudo-inverse's relative eigenvalue threshold, in the same squared units).
 * About 3 k (3 + 6) flops for k columns. */
static uint32_t range_basis(const hf_minpower_t *self, uint32_t k, hf_real_t e[HF_DOF][HF_DOF])
{
    hf_real_t r[HF_MAX_GEN][HF_DOF];
    hf_real_t top = HF_R(0.0);
    for (uint32_t q = 0; q < k; ++q) {
        const hf_mp_col_t *cq = &self->cols[q];
        r[q][0] = cq->c[0];
        r[q][1] = cq->c[1];
        r[q][2] = cq->c[2];
        top = hf_max(top, cq->winv * (r[q][0] * r[q][0] + r[q][1] * r[q][1] + r[q][2] * r[q][2]));
    }
    uint32_t rank = 0;
    while (rank < HF_DOF) {
        hf_real_t best = HF_R(0.0);
        uint32_t qb = 0;
        for (uint32_t q = 0; q < k; ++q) {
            const hf_real_t n2 =
                self->cols[q].winv * (r[q][0] * r[q][0] + r[q][1] * r[q][1] + r[q][2] * r[q][2]);
            if (n2 > best) {
                best = n2;
                qb = q;
            }
        }
        if (!(best > MP_EIG_TOL * top)) {
            break;
        }
        const hf_real_t inv =
            HF_R(1.0) / hf_sqrt(r[qb][0] * r[qb][0] + r[qb][1] * r[qb][1] + r[qb][2] * r[qb][2]);
        hf_real_t *u = e[rank];
        u[0] = r[qb][0] * inv;
        u[1] = r[qb][1] * inv;
        u[2] = r[qb][2] * inv;
        ++rank;
        for (uint32_t q = 0; q < k; ++q) {
            const hf_real_t d = r[q][0] * u[0] + r[q][1] * u[1] + r[q][2] * u[2];
            r[q][0] -= d * u[0];
            r[q][1] -= d * u[1];
            r[q][2] -= d * u[2];
        }
    }
    return rank;
}

/* y = M^+ rhs for the singular M = C W^-1 C^T of the free columns (Cholesky failed), without an
 * eigen-decomposition. With the range basis e (range_basis):
 *   rank 2: n = e0 x e1 spans null(M); M + s n n^T (s = trace M) is positive definite and its
 *           inverse is M^+ + n n^T / s, so y = (M + s n n^T)^-1 (rhs - n (n . rhs));
 *   rank 1: M = lambda e0 e0^T, y = e0 (e0 . rhs) / lambda;   rank 0: y = 0.
 * When the basis has three vectors (M above the eigenvalue threshold but its Cholesky pivot below
 * MP_CHOL_TOL) the weakest one, e2, is taken as the null direction, as a slightly larger
 * threshold would. About 1-2 k instructions on the tanker (the Jacobi pseudo-inverse of
 * hf_sym3_pinv it replaces: about 19 k). */
static void solve_singular(const hf_minpower_t *self, uint32_t k, const hf_mat3_t *m,
                           const hf_real_t rhs[HF_DOF], hf_real_t y[HF_DOF])
{
    hf_real_t e[HF_DOF][HF_DOF];
    const uint32_t rank = range_basis(self, k, e);
    y[0] = y[1] = y[2] = HF_R(0.0);
    if (rank == 0U) {
        return;
    }
    if (rank == 1U) {
        const hf_real_t *u = e[0];
        hf_real_t mu[HF_DOF];
        hf_mat3_vec(m, u, mu);
        const hf_real_t lam = u[0] * mu[0] + u[1] * mu[1] + u[2] * mu[2];
        if (lam > HF_R(0.0)) {
            const hf_real_t a = (u[0] * rhs[0] + u[1] * rhs[1] + u[2] * rhs[2]) / lam;
            y[0] = a * u[0];
            y[1] = a * u[1];
            y[2] = a * u[2];
        }
        return;
    }
    hf_real_t n[HF_DOF];
    if (rank == 3U) {
        n[0] = e[2][0];
        n[1] = e[2][1];
        n[2] = e[2][2];
    } else {
        n[0] = e[0][1] * e[1][2] - e[0][2] * e[1][1];
        n[1] = e[0][2] * e[1][0] - e[0][0] * e[1][2];
        n[2] = e[0][0] * e[1][1] - e[0][1] * e[1][0];
    }
    const hf_real_t sc = m->m[0][0] + m->m[1][1] + m->m[2][2];
    hf_mat3_t a = *m;
    for (uint32_t i = 0; i < HF_DOF; ++i) {
        for (uint32_t j = 0; j < HF_DOF; ++j) {
            a.m[i][j] += sc * n[i] * n[j];
        }
    }
    const hf_real_t nr = n[0] * rhs[0] + n[1] * rhs[1] + n[2] * rhs[2];
    const hf_real_t pr[HF_DOF] = {rhs[0] - nr * n[0], rhs[1] - nr * n[1], rhs[2] - nr * n[2]};
    hf_mat3_t l;
    if (hf_chol3_factor(&a, MP_CHOL_TOL, &l) == HF_OK) {
        hf_chol3_solve(&l, pr, y);
        /* remove the n component left by rounding: y in range(M) */
        const hf_real_t ny = n[0] * y[0] + n[1] * y[1] + n[2] * y[2];
        y[0] -= ny * n[0];
        y[1] -= ny * n[1];
        y[2] -= ny * n[2];
    }
}

/* Minimum-power solution over the free columns for rhs ([DP-tanker] eq. 23 on the reduced problem):
 * y = (C W^-1 C^T)^-1 rhs, value_j = w_j^-1 c_j . y. When the free columns lost rank, the
 * pseudo-inverse solution (least squares, flagged by the residual check of the pass) by
 * solve_singular, charged HF_MP_PINV_UNITS in all (the caller spent one); when the budget cannot
 * pay for it y = 0 (the free columns give nothing, the pass is not met, the step ends with the
 * best result found so far). */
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
    } else if (HF_MP_PINV_UNITS <= 1U || hf_mp_spend_n(self, HF_MP_PINV_UNITS - 1U)) {
        self->err.pinv++;
        solve_singular(self, k, &m, rhs, y);
    } else {
        y[0] = y[1] = y[2] = HF_R(0.0);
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
    case MP_MODE_AXIAL:
        *fx = self->val[i][0];
        break;
    case MP_MODE_AZ:
        *fx = self->val[i][0];
        *fy = self->val[i][1];
        break;
    case MP_MODE_DIR:
    case MP_MODE_ASTERN:
        *fx = self->val[i][0] * hf_cos(self->ang[i]);
        *fy = self->val[i][0] * hf_sin(self->ang[i]);
        break;
    case MP_MODE_FIXED:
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
        if (self->mode[i] == MP_MODE_OFF) {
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
    (void)hf_mp_spend(self); /* counted; the caller's loop stops at the budget */
    hf_real_t tau_fix[HF_DOF];
    const uint32_t k = build_cols(self, tau_fix);
    if (k > 0U) {
        const hf_real_t rhs[HF_DOF] = {tau_n[0] - tau_fix[0], tau_n[1] - tau_fix[1],
                                       tau_n[2] - tau_fix[2]};
        solve_free(self, k, rhs);
    }
    return pass_cost(self);
}

/* Rudder procedure ([DP-tanker] section 4): the first main propeller whose virtual azimuth leaves
 * its rudder cone changes mode. Returns true when a mode changed (the caller re-solves). */
static bool rudder_step(hf_minpower_t *self, const hf_real_t tau_n[HF_DOF], uint32_t *flags)
{
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        if (self->mode[i] != MP_MODE_AZ || self->type[i] != (uint8_t)HF_THR_MAIN_RUDDER) {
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
            self->mode[i] = MP_MODE_ASTERN;
            self->ang[i] = self->dir[i];
            if (self->cfg.rudder_mode == HF_MP_RUDDER_FREE) {
                const hf_real_t cost_astern = solve_modes(self, tau_n);
                self->mode[i] = MP_MODE_DIR;
                self->ang[i] = a_lim;
                const hf_real_t cost_dir = solve_modes(self, tau_n);
                if (!(cost_dir < cost_astern)) {
                    self->mode[i] = MP_MODE_ASTERN;
                    self->ang[i] = self->dir[i];
                } else {
                    *flags |= HF_MP_FLAG_RUDDER_LIMIT;
                }
            }
            return true;
        }
        *flags |= HF_MP_FLAG_RUDDER_LIMIT;
        if (self->cfg.rudder_mode == HF_MP_RUDDER_PAPER) {
            /* The paper: set the angle to the closest limit, compute the virtual thruster's force
             * components there with the SAME magnitude (capped at the rating), remove them from
             * the problem and re-solve the reduced problem for the other thrusters. */
            const hf_real_t cap = hf_sqrt(self->winv[i]); /* max_fwd / f_ref */
            const hf_real_t fm = hf_min(mag, cap);
            self->mode[i] = MP_MODE_FIXED;
            self->fix[i][0] = fm * hf_cos(a_lim);
            self->fix[i][1] = fm * hf_sin(a_lim);
        } else {
            /* Better variant: the direction is fixed, the magnitude stays a free variable. */
            self->mode[i] = MP_MODE_DIR;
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
        if (md == MP_MODE_OFF || md == MP_MODE_FIXED) {
            continue;
        }
        const hf_real_t hi = hf_sqrt(self->winv[i]); /* max_fwd / f_ref */
        const hf_real_t lo = (md == MP_MODE_DIR) ? HF_R(0.0) : self->max_rev[i] / self->f_ref;
        hf_real_t r;
        if (md == MP_MODE_AZ) {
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
    case MP_MODE_AXIAL: {
        const hf_real_t lo = -self->max_rev[i] / self->f_ref;
        self->fix[i][0] = hf_clamp(self->val[i][0], lo, hi);
        self->fix[i][1] = HF_R(0.0);
        break;
    }
    case MP_MODE_AZ: {
        /* Keep the direction, scale the magnitude to the rating (redistributed inverse). */
        const hf_real_t s = HF_R(1.0) / worst_r; /* worst_r = |f| / max_fwd */
        self->fix[i][0] = self->val[i][0] * s;
        self->fix[i][1] = self->val[i][1] * s;
        break;
    }
    case MP_MODE_DIR:
    case MP_MODE_ASTERN: {
        const hf_real_t lo =
            (self->mode[i] == MP_MODE_DIR) ? HF_R(0.0) : -self->max_rev[i] / self->f_ref;
        const hf_real_t v = hf_clamp(self->val[i][0], lo, hi);
        self->fix[i][0] = v * hf_cos(self->ang[i]);
        self->fix[i][1] = v * hf_sin(self->ang[i]);
        break;
    }
    default:
        break;
    }
    self->mode[i] = MP_MODE_FIXED;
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

/* Compose the SI generalised thrusts of the pass state into pass_f (limits enforced) and
 * check T f = tau_n within MP_FEAS_TOL. */
static bool compose_and_check(hf_minpower_t *self, const hf_real_t tau_n[HF_DOF])
{
    for (uint32_t j = 0; j < self->T.m; ++j) {
        self->pass_f[j] = HF_R(0.0);
    }
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        if (self->mode[i] == MP_MODE_OFF) {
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
    const hf_real_t cost_as = hf_mp_cost(self, self->pass_f);
    const bool astern = main_astern(self, self->pass_f);
    copy_f(self->save_f, self->pass_f, self->T.m);
    uint32_t nf = 0;
    if (hf_mp_dual_newton(self, tau_n, astern, self->y_as, &nf, iters) &&
        compose_and_check(self, tau_n) && hf_mp_cost(self, self->pass_f) <= cost_as) {
        *flags = (*flags & ~(HF_MP_FLAG_SATURATED | HF_MP_FLAG_RUDDER_LIMIT)) | nf;
        return;
    }
    copy_f(self->pass_f, self->save_f, self->T.m);
}

/* One allocation pass for the normalised demand tau_n: closed form, then the rudder procedure
 * and the saturation loop (fix the worst violator at its limit, re-solve the rest). Writes the
 * SI result to pass_f. Returns true when T f = tau_n within MP_FEAS_TOL. */
bool hf_mp_run_pass(hf_minpower_t *self, const hf_real_t tau_n[HF_DOF], uint32_t *flags,
                    uint32_t *iters)
{
    for (uint32_t i = 0; i < self->n_thr; ++i) {
        self->fix[i][0] = self->fix[i][1] = HF_R(0.0);
        self->val[i][0] = self->val[i][1] = HF_R(0.0);
        self->ang[i] = self->dir[i];
        if (((self->ready >> i) & 1U) == 0U || self->T.thr_ncol[i] == 0U) {
            self->mode[i] = MP_MODE_OFF;
        } else {
            self->mode[i] = self->T.thr_ncol[i] == 1U ? MP_MODE_AXIAL : MP_MODE_AZ;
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
            if (!hf_mp_spend(self)) {
                break; /* work budget used up: the residual check below decides */
            }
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
        if (self->type[i] == (uint8_t)HF_THR_MAIN_RUDDER && self->mode[i] == MP_MODE_ASTERN) {
            astern = true;
        }
    }
    for (uint32_t attempt = 0; attempt < 2U; ++attempt) {
        const bool a = attempt == 0U ? astern : !astern;
        hf_real_t y0[HF_DOF];
        hf_mat3_vec(&self->minv, tau_n, y0); /* the unconstrained multiplier */
        if (hf_mp_dual_newton(self, tau_n, a, y0, flags, iters) && compose_and_check(self, tau_n)) {
            return true;
        }
        if (!self->has_main) {
            break;
        }
    }
    return false;
}
