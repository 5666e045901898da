/// @file hf_minpower_rudder.c
/// Minimum-power allocation ([DP-tanker] eq. 19-25): one main propeller at its rudder limit, by a
/// rank-one (Sherman-Morrison) update of the closed form.
/// See hf_minpower_internal.h for how the solver files fit together, docs/minpower.md for the
/// method.
#include "hf_minpower_internal.h"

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
 * and f_j = w_j c_j . y' ([DP-tanker] eq. 23 on the modified problem). A ray solution is optimal
 * when the thrust along it is >= 0 and the multiplier of "nothing across the ray", w c_b . y',
 * points out of the cone (the wish lies beyond that limit). In the astern half-plane the shaft axis
 * is the other candidate (astern along -x only) and the cheaper one is kept, as in the general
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

bool hf_mp_fast_rudder(hf_minpower_t *self, const hf_real_t tau[HF_DOF], const hf_real_t tn[HF_DOF],
                       uint32_t i, hf_minpower_output_t *out)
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
