/// @file hf_walsh.h
/// Walsh-matrix thrust allocation ([ROV-Walsh], the "Ukwial" ROV; docs/walsh.md restates the
/// equations the paper lost).
///
/// For a layout whose d x n configuration matrix factors as T = Q W' (Q = diag(q_j), W' = d
/// distinct rows of the sequency-ordered n x n Walsh matrix W, n = 2^p), the minimum-norm
/// allocation is
///
///     f* = T^+ tau = (1/n) W'^T Q^-1 tau                                     ([ROV-Walsh] eq. 13)
///
/// computed here as d scalings u_j = tau_j / (n q_j) followed by one fast Walsh-Hadamard
/// transform (n log2 n additions/subtractions, no multiplies). Failed thrusters are handled in
/// the null space N of T (the Walsh rows T does not use, [ROV-Walsh] eq. 14-16, generalised):
///
///     f = f* + W_N^T lambda,   W_N[:,F]^T lambda = -f*_F   (minimum-norm lambda)
///
/// Since lambda depends linearly on f*_F, the correction is precomputed per failure set as
/// f = f* + E f*_F (n x |F| multiply-adds per tick; one failure: f = f* - f*_k c). When the
/// failure set leaves the vessel under-actuated (|F| > n-d, or W_N[:,F] singular) the allocator
/// switches to a prioritised least-squares fallback and says so in every output.
///
/// Units: tau rows are in the units of the rows of T (N, N, N m for the horizontal plane);
/// thrusts f in N. Walsh thruster i is column i of T and bit i of every mask here: the masks are
/// column masks (hf_col_mask_t). Used through hf_alloc.h, a vessel's thruster readiness is
/// converted to columns there (hf_cfgmat_columns_of).
///
/// Usage:
///     hf_walsh_config_t cfg;  hf_walsh_config_default(&cfg, 4, 3);  fill cfg.t, limits
///     hf_walsh_t w;           if (hf_walsh_init(&w, &cfg) != HF_OK) use minimum-power instead
///     hf_walsh_set_failed(&w, mask);           only when the failure set changes
///     hf_walsh_step(&w, tau, &out);            every tick (checks, clamps, achieved tau)
///     hf_walsh_alloc(&w, tau, f);              the bare hot path (no checks, no limits)
#ifndef HF_WALSH_H
#define HF_WALSH_H

#include "hf_fixed.h"
#include "hf_geometry.h"
#include "hf_types.h"
#include "hf_vessel.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Largest Walsh order n (number of thrusters in one Walsh allocator). A power of two.
#ifndef HF_WALSH_MAX_N
#define HF_WALSH_MAX_N 16
#endif
/// log2(HF_WALSH_MAX_N).
#ifndef HF_WALSH_MAX_LOG2N
#define HF_WALSH_MAX_LOG2N 4
#endif
/// Largest number of DOFs (rows of T). >= 6 so an 8-thruster 6-DOF vectored frame fits.
#ifndef HF_WALSH_MAX_D
#define HF_WALSH_MAX_D 6
#endif
#if HF_WALSH_MAX_N != (1 << HF_WALSH_MAX_LOG2N) || HF_WALSH_MAX_N < 2 || HF_WALSH_MAX_N > 32
#error "HF_WALSH_MAX_N must be 2^HF_WALSH_MAX_LOG2N, in 2..32 (masks are 32-bit)"
#endif
#if HF_WALSH_MAX_D < 1 || HF_WALSH_MAX_D > HF_WALSH_MAX_N
#error "HF_WALSH_MAX_D must be in 1..HF_WALSH_MAX_N"
#endif

/// Default relative tolerance of the Walsh-structure test: every entry of row j of T must be
/// within tol * |q_j| of q_j * w_{r_j, i}. Float build: 1e-4 (a float T built from
/// cosines carries ~1e-7 relative error); double: 1e-6.
#if HF_REAL_IS_FLOAT
#define HF_WALSH_DEFAULT_TOL HF_R(1e-4)
#else
#define HF_WALSH_DEFAULT_TOL HF_R(1e-6)
#endif

/// What to do when a thrust exceeds its limit.
typedef enum {
    /// Clamp each thrust to [-max_rev, max_fwd] independently. Achieved tau = T f_clamped
    /// differs from the demand in magnitude and direction. Default.
    HF_WALSH_SAT_CLAMP = 0,
    /// Scale the whole thrust vector by the largest s in [0, 1] that keeps every thrust in its
    /// limits: achieved tau = s * tau_alloc keeps the direction of the (allocated) demand. A
    /// thruster with max_rev_N = 0 asked for reverse thrust gives s = 0 (use CLAMP then).
    HF_WALSH_SAT_SCALE = 1
} hf_walsh_sat_mode_t;

/// Per-tick allocation mode selected by hf_walsh_set_failed().
typedef enum {
    HF_WALSH_MODE_NOMINAL = 0,   ///< no failure: f = f* (eq. 13)
    HF_WALSH_MODE_NULLSPACE = 1, ///< failures absorbed in the null space (eq. 14-16), tau kept
    HF_WALSH_MODE_FALLBACK = 2   ///< under-actuated: prioritised least-squares tau (see below)
} hf_walsh_mode_t;

/// Configuration. Fill with hf_walsh_config_default() first, then set t and the limits.
typedef struct {
    uint32_t n; ///< thrusters (columns of T): 2^p, 2..HF_WALSH_MAX_N
    uint32_t d; ///< DOFs (rows of T): 1..HF_WALSH_MAX_D, d <= n
    hf_real_t t[HF_WALSH_MAX_D][HF_WALSH_MAX_N]; ///< T, row-major; rows 0..d-1, columns 0..n-1
    hf_real_t max_fwd_N[HF_WALSH_MAX_N];         ///< thrust limit at positive thrust, N, > 0
    hf_real_t max_rev_N[HF_WALSH_MAX_N];         ///< thrust magnitude limit in reverse, N, >= 0
    /// Relative tolerance of the structure test (see HF_WALSH_DEFAULT_TOL), in (0, 0.1].
    hf_real_t rel_tol;
    /// Axis priority of the under-actuated fallback, highest first: a permutation of 0..d-1.
    /// Default for d = 3 (X, Y, N): {2, 1, 0} = yaw, then sway, then surge. Default otherwise:
    /// the rows in reverse order (for 6-DOF X Y Z K M N: attitude before translation).
    uint8_t priority[HF_WALSH_MAX_D];
    hf_walsh_sat_mode_t sat_mode; ///< default HF_WALSH_SAT_CLAMP
} hf_walsh_config_t;

/// Output of one full allocation step.
typedef struct {
    hf_real_t f_N[HF_WALSH_MAX_N];          ///< thrust commands, N; [0, n) valid, always finite
                                            ///< and within [-max_rev, max_fwd]; failed = 0.0
    hf_real_t tau_achieved[HF_WALSH_MAX_D]; ///< T f_N (after limits), units of T's rows
    hf_col_mask_t saturated;                ///< bit i: thrust i exceeded its limit (CLAMP:
                                            ///< clamped; SCALE: before scaling)
    hf_real_t scale;                        ///< SAT_SCALE: factor applied (1 = none); CLAMP: 1
    /// HF_OK; HF_E_UNDERACTUATED when the fallback is in use (tau_achieved is the prioritised
    /// least-squares tau, not the demand); HF_E_ARG when tau had a NaN/Inf or was so large that
    /// the allocation overflowed (|tau| near the range of hf_real_t): all f_N = 0 then.
    hf_status_t status;
} hf_walsh_output_t;

/// Output of one fixed-point allocation step (hf_walsh_step_q31).
typedef struct {
    q31_t f[HF_WALSH_MAX_N];            ///< thrusts, Q31 of fixed.f_full_N; within limits
    q31_t tau_achieved[HF_WALSH_MAX_D]; ///< achieved tau, Q31 of fixed.cap[j] per axis
    hf_col_mask_t saturated;            ///< bit i: thrust i was clamped
    /// HF_OK; HF_E_UNDERACTUATED as in hf_walsh_output_t. When the failure set is one the
    /// fixed path does not implement (see hf_walsh_q31_supported) the step uses the real path
    /// and converts, so the result is still right; used_real is then true.
    hf_status_t status;
    bool used_real;
} hf_walsh_q31_output_t;

/// Error and event counters (monotonic, cleared by hf_walsh_reset).
typedef struct {
    uint32_t saturated;     ///< steps in which at least one thrust hit a limit
    uint32_t underactuated; ///< steps taken in fallback mode
    uint32_t bad_input;     ///< steps with a non-finite tau (zero thrust commanded)
} hf_walsh_err_t;

/// Fixed-point scaling, derived at init (docs/walsh.md, "Fixed point").
///  - thrust: f_q = f / f_full_N in Q31, f_full_N = max_i max(max_fwd_N[i], max_rev_N[i]);
///  - tau: tau_q_j = tau_j / cap[j] in Q31 with cap[j] = n |q_j| f_full_N, the largest |tau_j|
///    the layout can give in axis j alone when every thruster gives f_full_N. With this choice
///    the d scalings of eq. 13 become exact sign flips, f_q = H v with v[had_j] =
///    sign(q_j) tau_q_j (f_i / f_full = sum_j w_{r_j,i} sign(q_j) tau_j / cap_j), and the whole
///    allocation is additions and sign masks.
///  - exactness: the sums are formed in int64 (|f_i| <= 2 d 2^31 with one failure, far below
///    2^63) and saturated to Q31 once at the end, so within the Q31 range f_q is the exact
///    integer sum_j +-tau_q_j: no rounding at all (the test measures < 0.01 LSB against a
///    double reference). Beyond it f_q saturates to HF_Q31_MAX / HF_Q31_MIN, never wraps.
typedef struct {
    hf_real_t f_full_N;            ///< thrust full scale (Q31 1.0), N
    hf_real_t cap[HF_WALSH_MAX_D]; ///< tau full scale per axis (Q31 1.0), units of T's rows
    /// Guard bits: right shift of tau_q before the integer sums. 0: the sums are int64 and
    /// exact, so none is needed (kept so that error bounds written as d 2^(guard-1) LSB stay
    /// valid; the measured error is below 0.01 LSB).
    uint32_t guard;
    q31_t lim_fwd[HF_WALSH_MAX_N];     ///< max_fwd_N / f_full_N, Q31
    q31_t lim_rev[HF_WALSH_MAX_N];     ///< max_rev_N / f_full_N, Q31 (a magnitude)
    int32_t neg[HF_WALSH_MAX_D];       ///< 0 or -1: sign mask of q_j
    int32_t fail_neg[HF_WALSH_MAX_N];  ///< one failure k, n-d = 1: mask -1 where c_i = -1
    int32_t perm_neg[HF_WALSH_MAX_N];  ///< Hadamard position h -> sign mask of its q_j (0: null)
    int32_t perm_keep[HF_WALSH_MAX_N]; ///< Hadamard position h -> -1 if used by a row, 0 if null
} hf_walsh_fixed_t;

/// Allocator state. Caller-owned; all fields are private to hf_walsh.c except where a
/// comment says "read-only": n, d, row, q, null_row, mode, failed, fixed, err.
typedef struct {
    uint32_t n; ///< read-only: thrusters
    uint32_t d; ///< read-only: DOFs
    uint32_t log2n;
    uint8_t row[HF_WALSH_MAX_D];      ///< read-only: sequency index r_j of row j of T
    uint8_t had[HF_WALSH_MAX_D];      ///< Hadamard index of row j (bitrev(gray(r_j)))
    hf_real_t q[HF_WALSH_MAX_D];      ///< read-only: signed q_j (T row j = q_j W[r_j])
    hf_real_t s[HF_WALSH_MAX_D];      ///< 1 / (n q_j)
    uint8_t perm_idx[HF_WALSH_MAX_N]; ///< Hadamard position h -> row j of tau (0 if none)
    hf_real_t perm_s[HF_WALSH_MAX_N]; ///< Hadamard position h -> s_j (0 at a null row)
    uint8_t null_row[HF_WALSH_MAX_N]; ///< read-only: sequency indices of N (n-d of them)
    uint8_t null_had[HF_WALSH_MAX_N]; ///< their Hadamard indices
    hf_real_t t[HF_WALSH_MAX_D][HF_WALSH_MAX_N]; ///< copy of T (fallback, achieved tau)
    hf_real_t max_fwd_N[HF_WALSH_MAX_N];
    hf_real_t max_rev_N[HF_WALSH_MAX_N];
    uint8_t priority[HF_WALSH_MAX_D];
    hf_walsh_sat_mode_t sat_mode;

    hf_walsh_mode_t mode; ///< read-only: current mode
    hf_col_mask_t failed; ///< read-only: current failure set (bit i = column i)
    uint32_t n_failed;
    uint8_t failed_idx[HF_WALSH_MAX_N];
    /// NULLSPACE: f = f* + E f*_F, E = -W_N^T A^T (A A^T)^-1 with A = W_N[:,F]^T (n x |F|);
    /// one failure k: f = f* - f*_k c with c = -E[:, 0] (c_k = 1). FALLBACK: f = K tau (n x d).
    hf_real_t emat[HF_WALSH_MAX_N][HF_WALSH_MAX_N];
    hf_real_t corr1[HF_WALSH_MAX_N];
    hf_real_t kmat[HF_WALSH_MAX_N][HF_WALSH_MAX_D];
    /// Workspaces of hf_walsh_set_failed (Gram matrix, projector) and hf_walsh_step.
    hf_real_t ws_a[HF_WALSH_MAX_N][HF_WALSH_MAX_N];
    hf_real_t ws_b[HF_WALSH_MAX_N][HF_WALSH_MAX_N];
    hf_real_t ws_v[HF_WALSH_MAX_N];

    hf_walsh_fixed_t fixed; ///< read-only: fixed-point scaling
    hf_walsh_err_t err;     ///< read-only: counters
} hf_walsh_t;

/// Walsh matrix entry W_n[k][i] in sequency order, +1 or -1: (-1)^popcount(h & i) with
/// h = bitreverse_p(gray(k)), p = log2n. Requires k, i < 2^log2n <= 2^31. Cost O(p).
int32_t hf_walsh_entry(uint32_t log2n, uint32_t k, uint32_t i);

/// Hadamard (Sylvester) row index of sequency row k: bitreverse_p(k ^ (k >> 1)).
uint32_t hf_walsh_seq_to_had(uint32_t log2n, uint32_t k);

/// Fill w (row-major, n x n, n = 2^log2n <= HF_WALSH_MAX_N) with the sequency-ordered Walsh
/// matrix. HF_E_ARG on NULL or log2n out of range (0..HF_WALSH_MAX_LOG2N).
hf_status_t hf_walsh_matrix(uint32_t log2n, int8_t w[HF_WALSH_MAX_N][HF_WALSH_MAX_N]);

/// Defaults: given n, d; t zero; limits zero (must be set); rel_tol HF_WALSH_DEFAULT_TOL;
/// default priority (see hf_walsh_config_t); SAT_CLAMP. NULL cfg: no-op.
void hf_walsh_config_default(hf_walsh_config_t *cfg, uint32_t n, uint32_t d);

/// Detect T = Q W' and precompute the allocator.
/// Returns HF_OK; HF_E_ARG for NULL, n < 2, d < 1, d > n, a non-finite entry of T, a bad
/// tolerance or priority; HF_E_CAPACITY for n > HF_WALSH_MAX_N or d > HF_WALSH_MAX_D;
/// HF_E_RANGE for max_fwd_N <= 0, max_rev_N < 0 or non-finite limits;
/// HF_E_NOT_WALSH when n is not a power of two or a row of T is not (within rel_tol) a
/// multiple of one Walsh row (this includes a zero row); HF_E_SINGULAR when two rows of T
/// use the same Walsh row (rank < d). Any error means: use another allocator.
/// On error *self is left in a safe state (n = 0: every step gives zero thrust).
/// Cost O(d n^2).
hf_status_t hf_walsh_init(hf_walsh_t *self, const hf_walsh_config_t *cfg);

/// Convenience init for a vessel whose horizontal thrusters are all TUNNEL/FIXED (one
/// column each, e.g. the ROV X layout): T = cm->t (3 x cm->m), limits from vessel->thr of
/// each column's thruster. Column j of cm is Walsh thruster j (map failures with
/// hf_cfgmat_columns_of). opt may be NULL (defaults) or give rel_tol / priority / sat_mode
/// (its n, d, t and limits are ignored). Returns HF_E_NOT_WALSH if a column is an azimuth
/// or main-rudder column, or as hf_walsh_init.
hf_status_t hf_walsh_init_cfgmat(hf_walsh_t *self, const hf_cfgmat_t *cm, const hf_vessel_t *vessel,
                                 const hf_walsh_config_t *opt);

/// Back to all thrusters working; counters cleared. Keeps the configuration.
void hf_walsh_reset(hf_walsh_t *self);

/// Set readiness: `failed` is the set of failed Walsh thrusters, a column mask (bit i = column i
/// of T; from a vessel's thruster mask by hf_cfgmat_columns_of). Precomputes the
/// per-tick matrices for this set (cost O(n^3) worst case; call it only when the set
/// changes, not every tick).
/// Returns HF_OK when T restricted to the working thrusters keeps full rank d (mode
/// NOMINAL or NULLSPACE: tau is reproduced exactly); HF_E_UNDERACTUATED when it does not
/// (|F| > n-d, or W_N[:,F] singular): mode FALLBACK, the allocator stays usable and every
/// output reports HF_E_UNDERACTUATED; HF_E_ARG for NULL, an uninitialised allocator or bits
/// >= n (state unchanged).
hf_status_t hf_walsh_set_failed(hf_walsh_t *self, hf_col_mask_t failed);

/// Eq. 13 only, all thrusters assumed working (ignores the failure set): f = (1/n) W'^T Q^-1
/// tau. tau[d] in, f[n] out. d multiplies + n log2 n additions (specialised straight-line
/// code for n = 4). No checks: tau must be finite (NaN in gives NaN out), no limits. This is
/// the function to benchmark against a dense d x n matrix-vector product.
void hf_walsh_alloc_nominal(const hf_walsh_t *self, const hf_real_t *tau, hf_real_t *f);

/// The hot path with the current failure set, no limits, no checks (tau finite):
/// NOMINAL as hf_walsh_alloc_nominal; NULLSPACE adds n |F| multiply-adds (f = f* + E f*_F),
/// failed thrusts are exactly 0 and T f = tau to rounding; FALLBACK f = K tau (n d
/// multiply-adds), failed thrusts exactly 0.
void hf_walsh_alloc(const hf_walsh_t *self, const hf_real_t *tau, hf_real_t *f);

/// Full step: validate tau (non-finite -> zero thrust, status HF_E_ARG, err.bad_input++),
/// allocate (hf_walsh_alloc), apply limits per sat_mode, fill achieved tau, flags and
/// counters. Never fails; outputs are always finite and within limits.
void hf_walsh_step(hf_walsh_t *self, const hf_real_t *tau, hf_walsh_output_t *out);

/// True when the fixed path implements the current failure set with integer arithmetic
/// only: mode NOMINAL, or one failed thruster with n - d = 1.
bool hf_walsh_q31_supported(const hf_walsh_t *self);

/// Fixed-point allocation: tau_q[d] in Q31 of fixed.cap[j] -> f_q[n] in Q31 of
/// fixed.f_full_N. Integer additions and sign masks only (int64 sums, at most
/// n log2 n + n of them), exact within the Q31 range; every edge saturates (tau at or beyond
/// capacity gives saturated, never wrapped, thrusts). No limits applied. Supported sets only
/// (hf_walsh_q31_supported); otherwise f_q = 0.
void hf_walsh_alloc_q31(const hf_walsh_t *self, const q31_t *tau_q, q31_t *f_q);

/// Fixed-point full step: hf_walsh_alloc_q31 + clamp to the per-thruster limits + achieved
/// tau (Q31 per axis, by one more Walsh-Hadamard transform). For unsupported failure sets it
/// runs hf_walsh_step on the converted values (used_real = true).
void hf_walsh_step_q31(hf_walsh_t *self, const q31_t *tau_q, hf_walsh_q31_output_t *out);

#ifdef __cplusplus
}
#endif
#endif
