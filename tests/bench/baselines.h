/// @file baselines.h
/// Reference implementations the allocation benchmarks are compared against:
///  - a hand-written dense 4x3 matrix-vector product f = P tau (double, float, Q31), the
///    floor any allocator of a 4-thruster, 3-DOF layout is measured against;
///  - a weighted pseudo-inverse solved from scratch on every call with GSL's SVD
///    (gsl_linalg_SV_decomp on the scaled configuration matrix);
///  - NLopt SLSQP on the full constrained problem (thrust bounds, azimuth thrust circles, rudder
///    angle cone), cold-started on every call.
/// These are bench code, not firmware: they may allocate at init and use libgsl / libnlopt.
/// They do not depend on hf_real_t, so both the double and the float bench programs link them.
#ifndef HF_BENCH_BASELINES_H
#define HF_BENCH_BASELINES_H

#include <stddef.h>
#include <stdint.h>

#include <gsl/gsl_matrix.h>
#include <gsl/gsl_vector.h>
#include <nlopt.h>

#ifdef __cplusplus
extern "C" {
#endif

/// Largest number of columns (generalised thrusts) the GSL and NLopt baselines take.
#define HF_BL_MAX_COLS 32

// ---- dense 4x3 matrix-vector products ---------------------------------------------------------

/// f = P tau, P 4x3 row-major, double. 12 multiplications, 8 additions. No checks.
void hf_bl_dense43_f64(const double p[4][3], const double tau[3], double f[4]);

/// f = P tau, single precision.
void hf_bl_dense43_f32(const float p[4][3], const float tau[3], float f[4]);

/// Q31: f_i = sat_q31( (sum_j p_ij tau_j) >> (31 - shift) ), p and tau Q31, each Q62 product
/// halved to Q61 so the 3-term int64 sum cannot overflow; shift in 0..30 is the post-shift that
/// lets |P| reach 2^shift (CMSIS-DSP's postShift). Arithmetic right shifts (GCC and Clang define
/// >> of a negative value as arithmetic), saturation to [-2^31, 2^31 - 1].
void hf_bl_dense43_q31(const int32_t p[4][3], int shift, const int32_t tau[3], int32_t f[4]);

// ---- GSL weighted pseudo-inverse ---------------------------------------------------------------

/// Weighted minimum-norm solution of T f = tau: min f^T W f s.t. T f = tau, W = diag(w_j),
/// solved as f = S pinv(T S) tau with S = W^(-1/2), pinv by gsl_linalg_SV_decomp of (T S)^T.
typedef struct {
    size_t m;                    ///< columns of T
    double t[3][HF_BL_MAX_COLS]; ///< T, row-major
    double s[HF_BL_MAX_COLS];    ///< S = W^(-1/2) diagonal; 0 = column unavailable (failed)
    double rcond;                ///< singular values below rcond * s_max are dropped
    gsl_matrix *a;               ///< m x 3 work matrix ((T S)^T, then U)
    gsl_matrix *v;               ///< 3 x 3
    gsl_vector *sv, *work;       ///< singular values, SVD workspace
} hf_bl_wpinv_t;

/// Allocate the GSL workspaces (malloc, once). t is 3 x m row-major with row stride m; s as in
/// hf_bl_wpinv_t. Returns 0, or -1 on m out of 1..HF_BL_MAX_COLS, m < 3 or allocation failure.
int hf_bl_wpinv_init(hf_bl_wpinv_t *self, size_t m, const double *t, const double *s);

/// Solve from scratch: build (T S)^T, SVD, f = S U diag(1/sigma) V^T tau. Returns 0, or the
/// GSL error code. Cost: one 3-column SVD of an m x 3 matrix plus O(m) per call.
int hf_bl_wpinv_solve(hf_bl_wpinv_t *self, const double tau[3], double *f);

/// The solution matrix P (m x 3, row-major) with f = P tau, by three solves (set-up helper).
int hf_bl_wpinv_matrix(hf_bl_wpinv_t *self, double *p);

/// Free the GSL workspaces (NULL-safe, idempotent).
void hf_bl_wpinv_free(hf_bl_wpinv_t *self);

// ---- NLopt SLSQP -------------------------------------------------------------------------------

/// The constrained allocation problem
///   min sum_j w_j f_j^2  s.t.  T f = tau,  lo_j <= f_j <= hi_j,
///       f_a^2 + f_b^2 <= r^2 for each thrust circle (azimuth, main propeller),
///       |f_y| <= tan(delta_max) f_x for each rudder cone (main propeller with rudder).
/// SLSQP works on x_j = f_j / scale_j and on tau / tau_scale so that all terms are O(1).
typedef struct hf_bl_slsqp hf_bl_slsqp_t;

/// A constraint callback's data: the problem and the index of the circle / cone half-plane.
typedef struct {
    const hf_bl_slsqp_t *p;
    size_t k;
} hf_bl_cref_t;

struct hf_bl_slsqp {
    size_t m;
    double t[3][HF_BL_MAX_COLS];
    double w[HF_BL_MAX_COLS];
    double lo[HF_BL_MAX_COLS], hi[HF_BL_MAX_COLS]; ///< bounds, N (lo = hi = 0: failed column)
    double scale[HF_BL_MAX_COLS];                  ///< variable scaling, N (> 0)
    double tau_scale[3];                           ///< N, N, N m (> 0)
    size_t n_circle;
    size_t circle_a[8], circle_b[8];
    double circle_r[8];
    size_t n_cone;
    size_t cone_x[4], cone_y[4];
    double cone_tan[4];
    // solver state
    nlopt_opt opt;
    double tau_n[3];             ///< current tau / tau_scale
    double lo_n[HF_BL_MAX_COLS]; ///< scaled bounds
    double hi_n[HF_BL_MAX_COLS];
    double x[HF_BL_MAX_COLS]; ///< scaled solution
    double ftol_rel;          ///< stopping tolerance on the cost (relative)
    int last_result;          ///< nlopt_result of the last solve
    int last_evals;           ///< objective evaluations of the last solve
    hf_bl_cref_t circle_ref[8], cone_ref[8];
};

/// Create the NLopt object for the problem already filled in self (self must not move afterwards:
/// the constraint callbacks point into it) (m, t, w, lo, hi, scale,
/// tau_scale, circles, cones, ftol_rel; ftol_rel 0 selects 1e-12). Returns 0 or -1.
int hf_bl_slsqp_init(hf_bl_slsqp_t *self);

/// Solve from a cold start (x = 0). Writes f (N) and returns the cost sum w_j f_j^2, or NAN when
/// NLopt fails (self->last_result < 0). The equality residual is in hf_bl_slsqp_residual().
double hf_bl_slsqp_solve(hf_bl_slsqp_t *self, const double tau[3], double *f);

/// max_r |(T f - tau)_r| / tau_scale_r of a solution (relative equality residual).
double hf_bl_slsqp_residual(const hf_bl_slsqp_t *self, const double tau[3], const double *f);

/// Destroy the NLopt object (NULL-safe, idempotent).
void hf_bl_slsqp_free(hf_bl_slsqp_t *self);

#ifdef __cplusplus
}
#endif
#endif
