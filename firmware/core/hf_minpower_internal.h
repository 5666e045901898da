/// @file hf_minpower_internal.h
/// Internal to the minimum-power allocator (hf_minpower*.c); not part of the public API.
///
/// The allocator has four solvers, one file each, behind hf_minpower_step (hf_minpower.c: the
/// public functions, the factors of the ready set and the search for infeasible demands):
///  - hf_minpower_closed.c   closed form with no active limit ([DP-tanker] eq. 23), the common tick
///  - hf_minpower_rudder.c   one main propeller at its rudder limit: rank-one update of the 3x3
///  system
///  - hf_minpower_dual.c     exact convex solver: semi-smooth Newton on the 3 dual variables
///  - hf_minpower_active.c   the general active-set pass ([DP-tanker] section 4 rudder procedure,
///                           saturation loop), polished by the dual solver
///
/// Internally everything is non-dimensional so that one source is accurate in float and double:
/// forces are divided by f_ref (largest rating), moments by f_ref * l_ref (largest arm). Then
/// the normalised T W^-1 T^T has entries of order one.
#ifndef HF_MINPOWER_INTERNAL_H
#define HF_MINPOWER_INTERNAL_H

#include "hf_linalg.h"
#include "hf_math.h"
#include "hf_minpower.h"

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

/// Per-thruster mode within one pass.
typedef enum {
    MP_MODE_OFF = 0,    ///< failed or no column: exactly zero
    MP_MODE_AXIAL = 1,  ///< tunnel / fixed: its one column, bounds [-max_rev, max_fwd]
    MP_MODE_AZ = 2,     ///< azimuth, or main propeller inside its rudder cone: (fx, fy) free
    MP_MODE_DIR = 3,    ///< main propeller: magnitude free along the clamped angle, [0, max_fwd]
    MP_MODE_ASTERN = 4, ///< main propeller along its shaft, [-max_rev, max_fwd] (astern: -x only)
    MP_MODE_FIXED = 5   ///< removed from the problem at the value in fix[]
} hf_mp_mode_t;

/* Normalised column j of T (moment row divided by l_ref). */
static inline void tcol(const hf_minpower_t *self, uint32_t j, hf_real_t c[HF_DOF])
{
    c[0] = self->coln[j][0];
    c[1] = self->coln[j][1];
    c[2] = self->coln[j][2];
}

/* Normalised column of a thrust at body angle a from thruster i's position. */
static inline void angle_col(const hf_minpower_t *self, uint32_t i, hf_real_t a,
                             hf_real_t c[HF_DOF])
{
    const hf_real_t ca = hf_cos(a);
    const hf_real_t sa = hf_sin(a);
    c[0] = ca;
    c[1] = sa;
    c[2] = (self->px[i] * sa - self->py[i] * ca) / self->l_ref;
}

static inline void add_outer(hf_mat3_t *m, const hf_real_t c[HF_DOF], hf_real_t w)
{
    for (uint32_t r = 0; r < HF_DOF; ++r) {
        for (uint32_t s = 0; s < HF_DOF; ++s) {
            m->m[r][s] += w * c[r] * c[s];
        }
    }
}

static inline void to_norm(const hf_minpower_t *self, const hf_real_t tau[HF_DOF],
                           hf_real_t tn[HF_DOF])
{
    tn[0] = tau[0] / self->f_ref;
    tn[1] = tau[1] / self->f_ref;
    tn[2] = tau[2] / (self->f_ref * self->l_ref);
}

static inline hf_real_t inf_norm3(const hf_real_t v[HF_DOF])
{
    return hf_max(hf_max(hf_fabs(v[0]), hf_fabs(v[1])), hf_fabs(v[2]));
}

static inline bool tau_finite(const hf_real_t tau[HF_DOF])
{
    return hf_isfinite(tau[0]) && hf_isfinite(tau[1]) && hf_isfinite(tau[2]);
}

/* T f (SI). */
static inline void apply_T(const hf_minpower_t *self, const hf_real_t f[HF_MAX_GEN],
                           hf_real_t tau[HF_DOF])
{
    for (uint32_t r = 0; r < HF_DOF; ++r) {
        hf_real_t s = HF_R(0.0);
        for (uint32_t j = 0; j < self->T.m; ++j) {
            s += self->T.t[r][j] * f[j];
        }
        tau[r] = s;
    }
}

/* f^T W f of a result in the internal column order (T; hf_minpower_cost takes T0's). */
static inline hf_real_t hf_mp_cost(const hf_minpower_t *self, const hf_real_t f[HF_MAX_GEN])
{
    hf_real_t cost = HF_R(0.0);
    for (uint32_t j = 0; j < self->T.m; ++j) {
        const hf_real_t q = f[j] / self->max_fwd[self->T.col_thr[j]];
        cost += q * q;
    }
    return cost;
}

static inline void copy_f(hf_real_t dst[HF_MAX_GEN], const hf_real_t src[HF_MAX_GEN], uint32_t m)
{
    for (uint32_t j = 0; j < m; ++j) {
        dst[j] = src[j];
    }
}

/// Spend one unit of the step's work budget (one dual evaluation or one active-set solve).
/// false when it is used up (budget_hit is set then).
static inline bool hf_mp_spend(hf_minpower_t *self)
{
    if (self->work_left == 0U) {
        self->budget_hit = true;
        return false;
    }
    self->work_left--;
    self->work_used++;
    return true;
}

/// Spend n units at once (a costlier operation, e.g. HF_MP_PINV_UNITS - 1 on top of the unit of
/// the solve it belongs to). false, and nothing spent, when fewer than n are left (budget_hit
/// is set then and the rest of the budget is given up: the step ends).
static inline bool hf_mp_spend_n(hf_minpower_t *self, uint32_t n)
{
    if (self->work_left < n) {
        self->work_left = 0U;
        self->budget_hit = true;
        return false;
    }
    self->work_left -= n;
    self->work_used += n;
    return true;
}

/* ---- entry points of the solver files ------------------------------------------------------ */

/// Closed form over the current factors with the limit check (hf_minpower_closed.c). Writes the
/// complete output and returns true when no limit is active, or when only one main propeller's
/// rudder limit is (then by hf_mp_fast_rudder); false leaves the output to the other solvers.
bool hf_mp_fast_step(hf_minpower_t *self, const hf_real_t tau[HF_DOF], const hf_real_t tn[HF_DOF],
                     hf_minpower_output_t *out);

/// Main propeller i alone violates its rudder limit in the closed form (hf_minpower_rudder.c):
/// rank-one (Sherman-Morrison) solution on the limit ray. true: the output is complete.
bool hf_mp_fast_rudder(hf_minpower_t *self, const hf_real_t tau[HF_DOF], const hf_real_t tn[HF_DOF],
                       uint32_t i, hf_minpower_output_t *out);

/// The exact dual Newton solver from the unconstrained multiplier, forward half-plane
/// (hf_minpower_dual.c). true: the output is complete; false: infeasible or astern wanted.
bool hf_mp_fast_exact(hf_minpower_t *self, const hf_real_t tn[HF_DOF], hf_minpower_output_t *out);

/// Semi-smooth Newton on the dual from y_start (hf_minpower_dual.c). true when T f = tau_n within
/// a quarter of MP_FEAS_TOL: val/mode hold f(y), SATURATED / RUDDER_LIMIT OR-ed into *flags.
/// *iters grows by the iterations used.
bool hf_mp_dual_newton(hf_minpower_t *self, const hf_real_t tau_n[HF_DOF], bool astern,
                       const hf_real_t y_start[HF_DOF], uint32_t *flags, uint32_t *iters);

/// One general allocation pass for the normalised demand tau_n (hf_minpower_active.c): active
/// set, rudder procedure, saturation loop, dual polish / fallback. SI result in pass_f; true
/// when T f = tau_n within MP_FEAS_TOL.
bool hf_mp_run_pass(hf_minpower_t *self, const hf_real_t tau_n[HF_DOF], uint32_t *flags,
                    uint32_t *iters);

#endif
