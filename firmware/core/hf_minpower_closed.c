/// @file hf_minpower_closed.c
/// Minimum-power allocation ([DP-tanker] eq. 19-25): the closed form with no active limit, the
/// common tick. See hf_minpower_internal.h for how the solver files fit together, docs/minpower.md
/// for the method.
#include "hf_minpower_internal.h"

/* ---- fast paths ----------------------------------------------------------------------------
 * Taken when the factors are current and the ready set has full rank (FREE rudder mode for the
 * rudder and exact paths). Each either writes the complete output and returns true, or returns
 * false and leaves the output to the general path. */
/* Closed form with no active limit (the common tick): f = pinv tau (3 m multiply-adds), every
 * thruster checked without sqrt/atan2. T f = tau holds to rounding for this solution (the gain
 * is a right inverse of T at full rank), so tau_achieved is the demand itself. Falls to the
 * rudder update when only a main propeller's rudder limit is violated. */
bool hf_mp_fast_step(hf_minpower_t *self, const hf_real_t tau[HF_DOF], const hf_real_t tn[HF_DOF],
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
        return hf_mp_fast_rudder(self, tau, tn, last, out);
    }
    return false;
}
