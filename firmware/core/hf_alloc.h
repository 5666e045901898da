/// @file hf_alloc.h
/// Thrust allocation: one interface over both methods, in the spirit of PX4's ControlAllocation.
///
/// The vessel's geometry gives the configuration matrix T (hf_geometry.h); the method turns a
/// body-frame demand tau into generalised thrusts f with T f = tau as far as the limits allow:
///   - Walsh (hf_walsh.h, [ROV-Walsh] eq. 13-16): T = Q W' for the layout (the ROV X); a fixed
///     linear map, failures in the null space, thrusts clamped at their limits.
///   - minimum power (hf_minpower.h, [DP-tanker] eq. 19-25 and section 4): any layout; exact
///     limits, rudder limits, the axis priority for infeasible demands.
/// and the thruster mapping (hf_thrmap.h) turns f into per-thruster commands.
///
/// This module is the ONE place where the method is chosen (HF_ALLOC_AUTO: Walsh when T has
/// the structure), where thruster readiness is converted to the columns Walsh works on, and
/// where each method's result is mapped to one flag set and one status with the same meaning
/// for both. The controller (hf_controller.h) and the hf-core tool both allocate through it.
///
/// Usage:
///     hf_alloc_config_t cfg;  hf_alloc_config_default(&cfg);  cfg.method = vessel->alloc_method;
///     hf_alloc_t a;           hf_alloc_init(&a, vessel, &cfg);
///     hf_alloc_input_t in = {{X, Y, N}, ready_mask, NULL};
///     hf_alloc_step(&a, &in, &out);           every tick; never fails
///
/// No heap, no globals: everything lives in the caller's hf_alloc_t (16.8 kB in double,
/// 9.0 kB in float: the two methods share a union).
#ifndef HF_ALLOC_H
#define HF_ALLOC_H

#include "hf_geometry.h"
#include "hf_minpower.h"
#include "hf_thrmap.h"
#include "hf_types.h"
#include "hf_vessel.h"
#include "hf_walsh.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Output flags (bit set, hf_alloc_output_t.flags). Each has one meaning for both methods. The
/// values are those of the HF_MP_FLAG_* bits of the minimum-power output (same bit, same
/// meaning), so a flag word from either header reads the same.
/// At least one thruster is at its thrust limit. Walsh: a thrust was clamped (or the vector
/// scaled, HF_WALSH_SAT_SCALE), so tau_achieved differs from tau; minimum power: the optimum
/// lies on a limit, tau is still met unless HF_ALLOC_FLAG_INFEASIBLE is set too.
#define HF_ALLOC_FLAG_SATURATED (1U << 0)
/// The allocator showed that no thrust within the limits of the ready thrusters meets tau, and
/// returned its best effort by the axis priority (hf_minpower_config_t.priority). Only minimum
/// power searches the feasible set; Walsh (a linear map and a clamp) never sets it: read
/// SATURATED and compare tau_achieved with tau. Also set with NO_THRUSTER when tau != 0.
#define HF_ALLOC_FLAG_INFEASIBLE (1U << 1)
/// A main propeller's rudder angle is at its limit (minimum power only: Walsh layouts have no
/// main propellers).
#define HF_ALLOC_FLAG_RUDDER_LIMIT (1U << 2)
/// A main propeller pushes astern, along its shaft only (minimum power only).
#define HF_ALLOC_FLAG_ASTERN (1U << 3)
/// The ready thrusters span fewer than 3 DOF: tau_achieved is the prioritised part of tau in
/// their range (Walsh: its under-actuated fallback; minimum power: its priority projection).
#define HF_ALLOC_FLAG_UNDERACTUATED (1U << 4)
/// tau had a NaN or an infinity (or overflowed the allocation): every thrust is zero.
#define HF_ALLOC_FLAG_BAD_INPUT (1U << 5)
/// No ready thruster has a column in T: every thrust is zero (UNDERACTUATED is not set then).
#define HF_ALLOC_FLAG_NO_THRUSTER (1U << 6)
/// The allocator's work bound for one call ran out (minimum power: hf_minpower_config_t.
/// work_budget; Walsh has a fixed cost and never sets it): the result keeps every limit and is
/// the best found so far, possibly less good than an unbounded call (docs/alloc.md).
#define HF_ALLOC_FLAG_BUDGET (1U << 7)

/// One-word summary of the flags, by precedence: the first that applies.
typedef enum {
    HF_ALLOC_ST_OK = 0,            ///< tau met, no thruster at a limit
    HF_ALLOC_ST_SATURATED = 1,     ///< SATURATED (and none of the below)
    HF_ALLOC_ST_INFEASIBLE = 2,    ///< INFEASIBLE
    HF_ALLOC_ST_UNDERACTUATED = 3, ///< UNDERACTUATED
    HF_ALLOC_ST_NO_THRUSTER = 4,   ///< NO_THRUSTER
    HF_ALLOC_ST_BAD_INPUT = 5      ///< BAD_INPUT
} hf_alloc_status_t;

/// Configuration. Fill with hf_alloc_config_default(), then override.
typedef struct {
    /// HF_ALLOC_AUTO (default): Walsh when T has the Walsh structure (hf_walsh_init_cfgmat
    /// accepts it), minimum power otherwise. HF_ALLOC_WALSH: Walsh or an init error.
    /// HF_ALLOC_MINPOWER: minimum power. Usually vessel->alloc_method.
    hf_alloc_method_t method;
    /// Minimum-power options. Its axis priority (highest first) is also the priority of the
    /// Walsh under-actuated fallback, so both methods give up the same axis first.
    hf_minpower_config_t mp;
    hf_walsh_sat_mode_t walsh_sat_mode; ///< Walsh limit handling, default HF_WALSH_SAT_CLAMP
    hf_real_t walsh_rel_tol;            ///< Walsh structure test, default HF_WALSH_DEFAULT_TOL
} hf_alloc_config_t;

/// One allocation's input.
typedef struct {
    hf_real_t tau[HF_DOF]; ///< demand, body frame: X N, Y N, N N m; NaN/Inf -> BAD_INPUT
    /// Thruster readiness, by thruster index (bit i = hf_vessel_t.thr[i]; bits of absent
    /// thrusters are ignored). A thruster not ready gets exactly zero thrust and shaft speed in
    /// this very call; vertical thrusters' bits do not affect the horizontal allocation.
    hf_thr_mask_t ready;
    /// Current angle of each thruster in its command frame, rad (HF_MAX_THRUSTERS entries), for
    /// the mapping's choice between reversing and slewing (hf_thrmap_step); NULL: all zero.
    const hf_real_t *angle_rad;
} hf_alloc_input_t;

/// One allocation's output.
typedef struct {
    uint32_t m; ///< generalised thrusts (columns of T)
    /// Generalised thrusts in hf_cfgmat_t column order, N: [0, m) the result (columns of
    /// thrusters not ready exactly 0), [m, HF_MAX_GEN) zero. Always finite and within limits.
    hf_real_t f[HF_MAX_GEN];
    /// Per-thruster commands (thrust, angle, shaft speed) from f; vertical thrusters get zero
    /// (their commands belong to the depth loop), thrusters not ready zero thrust and speed.
    hf_thrmap_output_t thr;
    hf_real_t tau_achieved[HF_DOF]; ///< T f, N, N, N m (the demand itself when it is met)
    uint32_t flags;                 ///< HF_ALLOC_FLAG_* bits
    hf_alloc_status_t status;       ///< summary of flags (hf_alloc_status_of)
    uint32_t iterations; ///< minimum power: active-set + dual Newton iterations; Walsh: 1
    uint32_t passes;     ///< minimum power: allocation passes (1 when feasible); Walsh: 1
    uint32_t work;       ///< minimum power: work units spent (its work_budget); Walsh: 0
} hf_alloc_output_t;

/// Counters (monotonic, cleared by hf_alloc_reset).
typedef struct {
    uint32_t steps;
    uint32_t saturated;     ///< steps with SATURATED
    uint32_t infeasible;    ///< steps with INFEASIBLE
    uint32_t underactuated; ///< steps with UNDERACTUATED
    uint32_t no_thruster;   ///< steps with NO_THRUSTER
    uint32_t bad_input;     ///< steps with BAD_INPUT
    uint32_t ready_changes; ///< steps whose readiness differed from the previous step's
} hf_alloc_counters_t;

/// Allocator state. Caller-owned; fields marked read-only may be read, the rest is private.
typedef struct {
    hf_alloc_config_t cfg;
    bool configured;          ///< read-only: init succeeded
    hf_alloc_method_t method; ///< read-only: HF_ALLOC_WALSH or HF_ALLOC_MINPOWER (never AUTO)
    /// read-only: status of the Walsh structure test at init (HF_OK when T = Q W'; the init
    /// error otherwise, also when the method is minimum power).
    hf_status_t walsh_status;
    hf_cfgmat_t cm;               ///< read-only: T and the column <-> thruster maps
    hf_thr_mask_t all;            ///< read-only: the vessel's thrusters
    hf_thr_mask_t horizontal;     ///< read-only: thrusters with a column in T
    hf_thr_mask_t ready;          ///< readiness of the previous step (Walsh failure set)
    bool have_ready;              ///< false until the first step
    hf_status_t walsh_set_status; ///< last hf_walsh_set_failed result
    /// The method in use (method selects the member). read-only.
    union {
        hf_walsh_t walsh;
        hf_minpower_t mp;
    } u;
    /// The method's own output (init: the Walsh options). Private workspace.
    union {
        hf_walsh_output_t walsh;
        hf_minpower_output_t mp;
        hf_walsh_config_t walsh_opt;
    } ws;
    hf_thrmap_t map;         ///< thruster mapping
    hf_alloc_counters_t err; ///< read-only: counters
} hf_alloc_t;

/// Defaults: HF_ALLOC_AUTO, minimum-power defaults (hf_minpower_config_default), Walsh CLAMP
/// with HF_WALSH_DEFAULT_TOL. NULL: no-op.
void hf_alloc_config_default(hf_alloc_config_t *cfg);

/// Build T for the vessel, choose the method (cfg->method, see hf_alloc_config_t), build it and
/// the thruster mapping. cfg NULL means defaults. The vessel is read here only (not kept).
/// Returns HF_OK; HF_E_ARG (NULL self/vessel, bad method or options); HF_E_NOT_WALSH /
/// HF_E_SINGULAR (method WALSH on a layout without the structure) or any other
/// hf_walsh_init_cfgmat / hf_minpower_init / hf_thrmap_init / hf_cfgmat_build error. On error
/// configured is false and every step commands zero thrust with BAD_INPUT. All thrusters start
/// ready. Cost: O(n_thrusters) plus the method's factorisation.
hf_status_t hf_alloc_init(hf_alloc_t *self, const hf_vessel_t *vessel,
                          const hf_alloc_config_t *cfg);

/// All thrusters ready again, the method's and the mapping's state and the counters cleared.
void hf_alloc_reset(hf_alloc_t *self);

/// Allocate in->tau over the thrusters ready in in->ready and map to thruster commands. A
/// changed readiness takes effect in this call (Walsh: its failure set is recomputed, O(n^3)
/// once; minimum power: its factors). Never fails: every output value is finite and within
/// the thrusters' limits; the flags and status say what was given up. NULL self/in/out: no-op.
/// Cost: the method's (docs/alloc.md) plus the mapping, O(n_thrusters).
void hf_alloc_step(hf_alloc_t *self, const hf_alloc_input_t *in, hf_alloc_output_t *out);

/// Use azimuth idx (thruster index) at the fixed angle angle_rad (command frame, rad: the angle
/// its drive reports, e.g. stuck there) from the next step on: minimum power allocates its thrust
/// along direction_rad + angle_rad only, within [-max_rev_N, max_fwd_N]
/// (hf_minpower_set_fixed_angle), and the mapping commands that signed thrust at that angle
/// (hf_thrmap_set_fixed_angle). Until hf_alloc_release_angle or hf_alloc_reset. Returns HF_OK;
/// HF_E_ARG (NULL, not configured, bad index, not an azimuth); HF_E_CONFIG when the method is
/// Walsh (its layouts have fixed thrusters only: nothing to fix); HF_E_RANGE for a non-finite
/// angle. Nothing changes on error.
hf_status_t hf_alloc_set_fixed_angle(hf_alloc_t *self, uint32_t idx, hf_real_t angle_rad);

/// Azimuth idx free again from the next step. HF_E_ARG for NULL, not configured or a bad index.
hf_status_t hf_alloc_release_angle(hf_alloc_t *self, uint32_t idx);

/// Thrusters used at a fixed angle (0 for NULL or not configured).
hf_thr_mask_t hf_alloc_fixed_mask(const hf_alloc_t *self);

/// The status a flag word summarises (the precedence of hf_alloc_status_t).
hf_alloc_status_t hf_alloc_status_of(uint32_t flags);

/// Lower-case name of a status ("ok", "saturated", "infeasible", "underactuated",
/// "no_thruster", "bad_input"); "?" for an unknown value. Static string, never NULL.
const char *hf_alloc_status_str(hf_alloc_status_t st);

/// Lower-case name of flag bit k (0..7: "saturated", "infeasible", "rudder_limit", "astern",
/// "underactuated", "bad_input", "no_thruster", "budget"); NULL for k >= HF_ALLOC_FLAG_COUNT.
const char *hf_alloc_flag_str(uint32_t k);

/// Number of defined flag bits.
#define HF_ALLOC_FLAG_COUNT 8U

#ifdef __cplusplus
}
#endif
#endif
