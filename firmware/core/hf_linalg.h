/// @file hf_linalg.h
/// Small dense linear algebra for the allocators: 3x3 symmetric positive-definite Cholesky,
/// 3x3 symmetric eigen-decomposition (cyclic Jacobi) and pseudo-inverse. Static, no heap, no
/// stack arrays beyond a few 3x3 temporaries; every loop has a compile-time bound.
#ifndef HF_LINALG_H
#define HF_LINALG_H

#include "hf_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/// A 3x3 matrix, row-major (a struct so that const works on it in C99).
typedef struct {
    hf_real_t m[HF_DOF][HF_DOF];
} hf_mat3_t;

/// Jacobi sweeps of hf_sym3_eig (each sweep is three rotations; 3x3 converges in 4-6).
#define HF_LINALG_JACOBI_SWEEPS 12

/// Cholesky factor a = L L^T of a symmetric 3x3 matrix (only the lower triangle is read).
/// Returns HF_E_SINGULAR when a pivot is <= tol_rel * max(diag(a)) or non-finite (l is then
/// unusable), HF_OK otherwise. tol_rel >= 0. Cost: 3 sqrt, ~15 flops.
hf_status_t hf_chol3_factor(const hf_mat3_t *a, hf_real_t tol_rel, hf_mat3_t *l);

/// Solve L L^T x = b with a factor from hf_chol3_factor. x may alias b. Cost ~18 flops.
void hf_chol3_solve(const hf_mat3_t *l, const hf_real_t b[HF_DOF], hf_real_t x[HF_DOF]);

/// Inverse of L L^T (symmetric, full matrix written). Cost: three solves.
void hf_chol3_inverse(const hf_mat3_t *l, hf_mat3_t *inv);

/// Eigen-decomposition of a symmetric 3x3 matrix a = V diag(w) V^T by cyclic Jacobi
/// (at most HF_LINALG_JACOBI_SWEEPS sweeps). w sorted descending; column k of v is the unit
/// eigenvector of w[k]. Non-finite input gives non-finite output (callers check first).
void hf_sym3_eig(const hf_mat3_t *a, hf_real_t w[HF_DOF], hf_mat3_t *v);

/// Moore-Penrose pseudo-inverse of a symmetric positive semi-definite 3x3 matrix: eigenvalues
/// <= tol_rel * largest are treated as zero. Returns the numerical rank (0..3); a zero (or
/// non-finite) matrix gives rank 0 and a zero pinv.
uint32_t hf_sym3_pinv(const hf_mat3_t *a, hf_real_t tol_rel, hf_mat3_t *pinv);

/// y = a x for a 3x3 matrix. y must not alias x.
void hf_mat3_vec(const hf_mat3_t *a, const hf_real_t x[HF_DOF], hf_real_t y[HF_DOF]);

#ifdef __cplusplus
}
#endif
#endif
