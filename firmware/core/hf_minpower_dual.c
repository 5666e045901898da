/// @file hf_minpower_dual.c
/// Minimum-power allocation ([DP-tanker] eq. 19-25): the exact convex solver (semi-smooth Newton on
/// the dual) and the fast path that uses it when a limit other than one rudder is active. See
/// hf_minpower_internal.h for how the solver files fit together, docs/minpower.md for the method.
#include "hf_minpower_internal.h"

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
            self->mode[i] = MP_MODE_OFF;
        } else if (self->T.thr_ncol[i] == 1U) {
            self->mode[i] = MP_MODE_AXIAL;
        } else if (astern && self->type[i] == (uint8_t)HF_THR_MAIN_RUDDER) {
            self->mode[i] = MP_MODE_ASTERN;
            self->ang[i] = self->dir[i];
        } else {
            self->mode[i] = MP_MODE_AZ;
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
bool hf_mp_dual_newton(hf_minpower_t *self, const hf_real_t tau_n[HF_DOF], bool astern,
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
    if (!hf_mp_spend(self)) {
        return false;
    }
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
            if (!hf_mp_spend(self)) {
                return false;
            }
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
            if (!hf_mp_spend(self)) {
                return false;
            }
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

/* Any other active limit (FREE mode, main propellers ahead in the closed form): the exact
 * convex solver (dual Newton) from the unconstrained multiplier, in the forward half-plane, as
 * the general path would end after its active-set pass and polish. False (general path) when it
 * does not meet tau: infeasible demands, or astern needed. */
bool hf_mp_fast_exact(hf_minpower_t *self, const hf_real_t tn[HF_DOF], hf_minpower_output_t *out)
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
    if (!hf_mp_dual_newton(self, tn, false, y0, &flags, &iters)) {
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
