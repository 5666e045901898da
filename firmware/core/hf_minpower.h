/// @file hf_minpower.h
/// Minimum-power thrust allocation by Lagrange multipliers ([DP-tanker] eq. 19-25) with the
/// main-propeller-with-rudder procedure ([DP-tanker] section 4, Fig. 3), thrust saturation,
/// failed thrusters / power groups and an axis priority for infeasible demands.
///
/// Problem ([DP-tanker] eq. 19): minimise f^T W f subject to T f = tau, over the generalised
/// thrusts f of hf_geometry.h (one column per tunnel/fixed thruster, two (fx, fy) per azimuth and
/// per main propeller with rudder). W is diagonal, W_jj = 1 / max_fwd_N^2 of the column's thruster,
/// so that the weighting "has an inverse relationship with the maximum thrust" ([DP-tanker], after
/// eq. 19) and f^T W f is the sum of squared thrust utilisations (dimensionless).
/// Closed form of the KKT system ([DP-tanker] eq. 22-23):  f = W^-1 T^T (T W^-1 T^T)^-1 tau.
///
/// Per-call cost (hf_minpower_step, fast paths, FREE rudder mode): with no active constraint,
/// one 3 x m matrix-vector product on factors precomputed when the readiness mask or the
/// limits change plus a limit check without sqrt/atan2 (tanker, m = 9: ~390 instructions);
/// with only a rudder limit active, a rank-one (Sherman-Morrison) update of the 3x3 system
/// (~1,300); with any other limit active, the exact dual Newton solver, typically 3-4
/// iterations (~4,100). Otherwise (infeasible demands, astern, PAPER rudder mode, under-actuation)
/// the general active-set path: one 3x3 Cholesky solve per iteration, at most HF_MP_MAX_ITER
/// iterations per pass and at most HF_MP_MAX_PASSES passes. The whole step is bounded
/// by cfg.work_budget (default HF_MP_WORK_BUDGET = 1100 work units: dual evaluations,
/// separation checks and active-set solves, a rank-deficient solve HF_MP_PINV_UNITS). A unit
/// costs about 0.9-1.1 k instructions on the tanker (measured), so a step costs about 1.0 M
/// instructions at most; measured worst ticks (adversarial demands 0.97 M, an Env-III hour
/// 0.46 M), the one tick whose work exceeds its count, and the quality lost when the budget runs
/// out (HF_MP_FLAG_BUDGET) in docs/alloc.md "Worst-case tick".
/// No heap, no recursion, all workspaces inside hf_minpower_t. See docs/minpower.md.
#ifndef HF_MINPOWER_H
#define HF_MINPOWER_H

#include "hf_geometry.h"
#include "hf_linalg.h"
#include "hf_types.h"
#include "hf_vessel.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Bound on the active-set iterations of one allocation pass: every iteration either changes
/// the mode of a main propeller (at most twice each) or fixes one thruster at a limit.
#define HF_MP_MAX_ITER (3 * HF_MAX_THRUSTERS + 2)

/// Dual Newton iterations of the exact convex solver (saturated demands on the fast path, the
/// polish of an active-set pass with a limit active, and the fallback when that pass does not
/// meet tau; see docs/minpower.md).
#define HF_MP_NEWTON_ITER 40

/// Bisection steps on the scale of the yielding axis when the demand is infeasible
/// (resolution 2^-HF_MP_BISECT of that axis' demand).
#define HF_MP_BISECT 12

/// Bisection steps of the give-back when the demand is infeasible: each lower-priority axis
/// yielded entirely gets back the largest share of its (clamped) demand still producible with
/// the higher-priority axes fixed (resolution 2^-HF_MP_GIVEBACK_BISECT of that demand), after
/// one pass that tries the whole of it.
#define HF_MP_GIVEBACK_BISECT 8

/// Bound on the allocation passes of one hf_minpower_step: the first pass, one per axis to find
/// the yielding one, HF_MP_BISECT on its scale, and for each of the (at most HF_DOF - 1) axes
/// yielded entirely 1 + HF_MP_GIVEBACK_BISECT (1 + 3 + 12 + 2 * 9 = 34).
#define HF_MP_MAX_PASSES (1 + HF_DOF + HF_MP_BISECT + (HF_DOF - 1) * (1 + HF_MP_GIVEBACK_BISECT))

/// Work units charged for an active-set solve whose free columns lost rank (the least-squares
/// solve of the pseudo-inverse, by a range basis of the free columns instead of a Jacobi
/// eigen-decomposition: about 1-2 k instructions on the tanker against 0.5-1 k for the plain
/// solve; the Jacobi pseudo-inverse used before cost about 19 k and was counted as one unit,
/// docs/alloc.md "Worst-case tick"). When the budget cannot pay for it the solve is skipped
/// (the free columns stay at zero, the pass is not met) and the step ends with
/// HF_MP_FLAG_BUDGET, so that every unit costs at most about 1 k instructions.
#define HF_MP_PINV_UNITS 2U

/// Default work budget of one hf_minpower_step (hf_minpower_config_t.work_budget): dual
/// evaluations plus active-set solves. It bounds the worst tick (docs/alloc.md, "Worst-case
/// tick", for the measured instruction counts and the quality lost when it runs out).
#ifndef HF_MP_WORK_BUDGET
#define HF_MP_WORK_BUDGET 1100U
#endif

/// Output flags (bit set, hf_minpower_output_t.flags).
#define HF_MP_FLAG_SATURATED     (1U << 0) ///< at least one thruster is at its thrust limit
#define HF_MP_FLAG_INFEASIBLE    (1U << 1) ///< tau could not be met; tau_achieved differs
#define HF_MP_FLAG_RUDDER_LIMIT  (1U << 2) ///< a main propeller's rudder angle is at its limit
#define HF_MP_FLAG_ASTERN        (1U << 3) ///< a main propeller pushes astern (along -x only)
#define HF_MP_FLAG_UNDERACTUATED (1U << 4) ///< ready thrusters span fewer than 3 DOF
#define HF_MP_FLAG_BAD_INPUT     (1U << 5) ///< non-finite tau: output is all zero thrust
#define HF_MP_FLAG_NO_THRUSTER   (1U << 6) ///< no ready thruster at all: output is zero
/// The step's work budget ran out: the result keeps every limit and is the best found so far
/// (infeasible demands: the yielding axis at a coarser scale; feasible ones: the active-set
/// answer without the final polish), so it may cost more or give up more than an unbounded step.
#define HF_MP_FLAG_BUDGET (1U << 7)

/// How a main propeller with rudder is handled when its virtual azimuth angle exceeds the
/// rudder limit.
typedef enum {
    /// the paper's procedure: clamp the angle to the nearest limit, FIX the force components
    /// there (magnitude = the virtual azimuth's magnitude, capped at max_fwd_N), take them out
    /// of the problem (tau -= their effect) and re-solve the reduced problem for the others.
    HF_MP_RUDDER_PAPER = 0,
    /// The better variant (default): clamp the angle, keep the thrust magnitude FREE along the
    /// clamped direction (one axial column at that angle) and re-solve. Never costs more than
    /// HF_MP_RUDDER_PAPER on the same demand when no other limit is active.
    HF_MP_RUDDER_FREE = 1
} hf_mp_rudder_mode_t;

/// Configuration.
typedef struct {
    hf_mp_rudder_mode_t rudder_mode;
    /// Axes in the order they are KEPT when the demand is infeasible: priority[0] is kept
    /// longest, priority[2] yields first. Values 0 = surge X, 1 = sway Y, 2 = yaw N, a
    /// permutation. Default {2, 1, 0}: yaw kept first (a heading loss turns the hull beam-on
    /// to the weather and multiplies the load), then sway, then surge. Lexicographic: a
    /// lower-priority axis keeps the largest share still producible once the higher-priority
    /// axes are settled (HF_MP_GIVEBACK_BISECT), never zero just because it yielded first.
    uint8_t priority[HF_DOF];
    /// false (default, also what a zeroed struct gives): hf_minpower_step takes the fast
    /// paths (closed form with no active limit; rudder-only limit by a rank-one update).
    /// true: every call goes through the general active-set path (for tests and comparisons:
    /// both give the same result to rounding).
    bool general_only;
    /// Work budget of one step: dual-function evaluations plus active-set solves (each about
    /// 0.5-1 k instructions on the tanker). Default HF_MP_WORK_BUDGET; 0: unbounded (at most
    /// HF_MP_MAX_PASSES passes of HF_MP_MAX_ITER iterations and 2 dual solves each).
    /// When it runs out the step returns the best result found so far with HF_MP_FLAG_BUDGET.
    uint32_t work_budget;
} hf_minpower_config_t;

/// Result of one allocation.
typedef struct {
    uint32_t m;              ///< number of generalised thrusts (columns of T)
    hf_real_t f[HF_MAX_GEN]; ///< generalised thrusts in hf_cfgmat_t column order, N; the
                             ///< result is f[0 .. m-1] (the fast paths write only those; bad
                             ///< input, no thruster and the general path zero the rest)
    /// T f: N, N, N m. With no active limit the demand itself (equal to T f to rounding).
    hf_real_t tau_achieved[HF_DOF];
    hf_real_t cost;      ///< f^T W f = sum (f_j / max_fwd_j)^2, dimensionless
    uint32_t flags;      ///< HF_MP_FLAG_* bits
    uint32_t iterations; ///< active-set iterations + dual Newton iterations (all passes)
    uint32_t passes;     ///< allocation passes (1 when tau was feasible)
    uint32_t work;       ///< work units spent (see hf_minpower_config_t.work_budget)
} hf_minpower_output_t;

/// Counters (never reset by step; cleared by hf_minpower_reset).
typedef struct {
    uint32_t steps;
    uint32_t saturated;
    uint32_t infeasible;
    uint32_t rudder_limited;
    uint32_t underactuated;
    uint32_t bad_input;
    uint32_t refactor; ///< times the precomputed factors were rebuilt
    uint32_t budget;   ///< steps whose work budget ran out
    uint32_t pinv;     ///< active-set solves that fell back to the 3x3 pseudo-inverse
} hf_minpower_counters_t;

/// One working column of an allocation pass (internal; in the header for static sizing).
typedef struct {
    hf_real_t c[HF_DOF]; ///< normalised column of T
    hf_real_t winv;      ///< normalised W^-1 entry
    uint8_t thr;         ///< thruster index
    uint8_t slot;        ///< 0: x/axial value, 1: y value
} hf_mp_col_t;

/// One evaluation of the dual function of the exact solver (internal; in the header for static
/// sizing).
typedef struct {
    hf_real_t tf[HF_DOF]; ///< T f(y), normalised
    hf_mat3_t h;          ///< generalised Hessian sum T_i J_i T_i^T of -g
    hf_real_t g;          ///< dual value (maximised)
    uint32_t nsat;        ///< thrusters at a thrust limit (interval end, disc edge)
    uint32_t nray;        ///< main propellers on a rudder-limit ray
} hf_mp_dual_t;

/// Allocator state. Caller-owned; initialise with hf_minpower_init. Everything below the
/// public functions is internal (in the header for static sizing only). 11,568 bytes (double),
/// 5,960 (float).
typedef struct {
    hf_minpower_config_t cfg;
    hf_cfgmat_t T; ///< SI configuration matrix (hf_geometry.h)
    uint32_t n_thr;
    uint8_t type[HF_MAX_THRUSTERS];      ///< hf_thruster_type_t
    hf_real_t max_fwd[HF_MAX_THRUSTERS]; ///< N (current, see hf_minpower_set_limits)
    hf_real_t max_rev[HF_MAX_THRUSTERS]; ///< N
    hf_real_t dir[HF_MAX_THRUSTERS];     ///< direction_rad
    hf_real_t amin[HF_MAX_THRUSTERS];    ///< rudder limits relative to dir, rad
    hf_real_t amax[HF_MAX_THRUSTERS];
    hf_real_t px[HF_MAX_THRUSTERS]; ///< position, m
    hf_real_t py[HF_MAX_THRUSTERS];
    hf_real_t f_ref;    ///< force scale, N (largest max_fwd at init)
    hf_real_t l_ref;    ///< moment-arm scale, m (largest |x|, |y|, >= 1)
    hf_mask_t all_mask; ///< thrusters that have columns
    bool has_main;      ///< at least one main propeller with rudder
    /* The vessel's own values, kept while a fixed angle replaces them
     * (hf_minpower_set_fixed_angle): T above is the matrix the solvers use (a fixed azimuth: one
     * axial column), T0 the vessel's, in whose column order every output is given. */
    hf_cfgmat_t T0;
    uint8_t type0[HF_MAX_THRUSTERS];
    hf_real_t dir0[HF_MAX_THRUSTERS];
    hf_real_t amin0[HF_MAX_THRUSTERS];
    hf_real_t amax0[HF_MAX_THRUSTERS];
    hf_mask_t fixed_mask; ///< azimuths used at a fixed angle

    /* Geometry-only data (init). */
    hf_real_t coln[HF_MAX_GEN][HF_DOF];       ///< normalised columns of T (moment row / l_ref)
    hf_real_t cdir[HF_MAX_THRUSTERS];         ///< cos direction_rad
    hf_real_t sdir[HF_MAX_THRUSTERS];         ///< sin direction_rad
    hf_real_t tmin[HF_MAX_THRUSTERS];         ///< tan angle_min_rad (main propeller)
    hf_real_t tmax[HF_MAX_THRUSTERS];         ///< tan angle_max_rad
    hf_real_t rlim[HF_MAX_THRUSTERS][2][2];   ///< shaft-frame unit rays at [0] min, [1] max
    hf_real_t blim[HF_MAX_THRUSTERS][2][2];   ///< body-frame unit rays (cos, sin of dir + limit)
    hf_real_t cast[HF_MAX_THRUSTERS][HF_DOF]; ///< normalised column along the shaft (main)

    /* Factors for the current readiness mask (rebuilt when it or a limit changes). */
    bool valid;
    hf_mask_t ready;
    uint32_t rank;                       ///< numerical rank of T over the ready columns
    hf_real_t winv[HF_MAX_THRUSTERS];    ///< normalised W^-1 per thruster, (max_fwd/f_ref)^2
    hf_mat3_t minv;                      ///< (T W^-1 T^T)^-1 (or ^+), normalised
    hf_mat3_t mfull;                     ///< normalised T W^-1 T^T over the ready columns
    hf_real_t pinv[HF_MAX_GEN][HF_DOF];  ///< normalised W^-1 T^T (T W^-1 T^T)^-1 (or ^+)
    hf_real_t hi_n[HF_MAX_THRUSTERS];    ///< max_fwd / f_ref
    hf_real_t lo_n[HF_MAX_THRUSTERS];    ///< max_rev / f_ref
    hf_real_t wc[HF_MAX_GEN];            ///< cost weight of each column, 1 / winv of its owner
    hf_real_t wi[HF_MAX_THRUSTERS];      ///< 1 / winv per thruster
    uint32_t n_act;                      ///< ready thrusters with columns
    uint32_t n_cols_thr;                 ///< thrusters with columns (ready or not)
    uint8_t act[HF_MAX_THRUSTERS];       ///< their indices
    hf_real_t mthr[HF_MAX_THRUSTERS][6]; ///< thruster's part of T W^-1 T^T (00 01 02 11 12 22)

    /* Workspace of one pass. */
    uint8_t mode[HF_MAX_THRUSTERS];
    hf_real_t fix[HF_MAX_THRUSTERS][2]; ///< fixed force (normalised; axial value or body x, y)
    hf_real_t val[HF_MAX_THRUSTERS][2]; ///< current solution per thruster (normalised)
    hf_real_t ang[HF_MAX_THRUSTERS];    ///< clamped body direction of a main propeller, rad
    hf_mp_col_t cols[HF_MAX_GEN];
    hf_real_t best_f[HF_MAX_GEN]; ///< best feasible pass so far (SI)
    hf_real_t pass_f[HF_MAX_GEN]; ///< result of the current pass (SI)
    hf_real_t dual_tau[HF_DOF];   ///< demand of the dual Newton fallback (normalised)
    hf_real_t y_as[HF_DOF];       ///< multiplier of the last active-set solve (warm start)
    hf_real_t fv[HF_MAX_GEN];     ///< normalised closed-form / fast-path thrusts
    hf_real_t save_f[HF_MAX_GEN]; ///< active-set result while the exact solver runs (SI)
    hf_mp_dual_t dual_buf[2];     ///< current and trial point of the dual Newton iteration
    uint32_t work_left;           ///< work budget left in this step
    uint32_t work_used;           ///< work spent in this step
    bool budget_hit;              ///< the budget ran out in this step

    hf_minpower_counters_t err;
} hf_minpower_t;

/// Defaults: HF_MP_RUDDER_FREE, priority {2, 1, 0} (yaw, sway, surge), general_only false,
/// work_budget HF_MP_WORK_BUDGET.
void hf_minpower_config_default(hf_minpower_config_t *cfg);

/// Build the allocator for a vessel. cfg NULL means defaults. All thrusters start ready.
/// Returns HF_E_ARG (NULL vessel/self, bad priority permutation), HF_E_RANGE (max_fwd_N <= 0,
/// max_rev_N < 0, non-finite limits, rudder limits not within (-pi/2, pi/2) or min > max),
/// HF_E_CAPACITY / HF_E_CONFIG from hf_cfgmat_build. Vertical thrusters are ignored.
/// Cost: O(n_thrusters) plus one factorisation.
hf_status_t hf_minpower_init(hf_minpower_t *self, const hf_vessel_t *vessel,
                             const hf_minpower_config_t *cfg);

/// Clear the counters and mark all thrusters ready again (factors rebuilt on the next step).
void hf_minpower_reset(hf_minpower_t *self);

/// Change a thruster's limits at run time (derating, power limitation); takes effect on the
/// next step (the weights W change too, the factors are rebuilt once). idx is the thruster
/// index (not id). Returns HF_E_ARG for a bad index, HF_E_RANGE for max_fwd_N <= 0,
/// max_rev_N < 0 or non-finite values (nothing changed then).
hf_status_t hf_minpower_set_limits(hf_minpower_t *self, uint32_t idx, hf_real_t max_fwd_N,
                                   hf_real_t max_rev_N);

/// Use azimuth idx (thruster index) as a fixed-direction thruster: its thrust along the body
/// angle body_angle_rad (direction_rad + the azimuth angle it reports, rad; wrapped to
/// [-pi, pi]) within [-max_rev_N, max_fwd_N], as a stuck azimuth still pushes along the angle it
/// is stuck at (docs/minpower.md, "A stuck azimuth"). Internally it becomes a fixed thruster
/// (one axial column of T along that angle, bounds [-max_rev, max_fwd], weight 1 / max_fwd^2);
/// the outputs stay in the vessel's column order (its (fx, fy) = t (cos, sin) of the angle).
/// Takes effect on the next step (factors rebuilt once; setting the same angle again costs
/// nothing).
/// Returns HF_E_ARG for NULL, a bad index or a thruster that is not an azimuth, HF_E_RANGE for
/// a non-finite angle (nothing changed then). hf_minpower_reset releases every fixed angle.
hf_status_t hf_minpower_set_fixed_angle(hf_minpower_t *self, uint32_t idx,
                                        hf_real_t body_angle_rad);

/// Release a fixed angle (hf_minpower_set_fixed_angle): azimuth idx is free again from the next
/// step. HF_OK also when it was not fixed; HF_E_ARG for NULL or a bad index.
hf_status_t hf_minpower_release_angle(hf_minpower_t *self, uint32_t idx);

/// Allocate tau = [X N, Y N, N N m] (body frame) over the thrusters in ready_mask (bit i =
/// thruster index i; bits of vertical or absent thrusters are ignored). Failed thrusters get
/// exactly zero. A changed mask is taken into account in this very call (factors rebuilt).
/// Never fails: non-finite tau gives zero thrust and HF_MP_FLAG_BAD_INPUT; an infeasible tau
/// gives the best effort by the priority with HF_MP_FLAG_INFEASIBLE. Every output value is
/// finite and no thruster exceeds its limit (tunnel: max_fwd/max_rev by sign; azimuth:
/// magnitude <= max_fwd; main: forward magnitude <= max_fwd within the rudder limits, astern
/// only along -x with magnitude <= max_rev).
void hf_minpower_step(hf_minpower_t *self, const hf_real_t tau[HF_DOF], hf_mask_t ready_mask,
                      hf_minpower_output_t *out);

/// The bare closed form f = W^-1 T^T (T W^-1 T^T)^-1 tau ([DP-tanker] eq. 23) over the thrusters in
/// ready_mask, ignoring every limit and the rudder: the "no active constraint" kernel for
/// benchmarks and references. out->f has out->m entries (SI, N); failed columns are zero;
/// out->flags has HF_MP_FLAG_UNDERACTUATED when rank < 3 (then a priority-damped least
/// squares). Cost: 3 m multiply-adds when the factors are current (same mask as last call).
/// Non-finite tau gives zero f and HF_MP_FLAG_BAD_INPUT.
void hf_minpower_solve_eq(hf_minpower_t *self, const hf_real_t tau[HF_DOF], hf_mask_t ready_mask,
                          hf_minpower_output_t *out);

/// f^T W f of a generalised thrust vector (SI), dimensionless.
hf_real_t hf_minpower_cost(const hf_minpower_t *self, const hf_real_t f[HF_MAX_GEN]);

#ifdef __cplusplus
}
#endif
#endif
