/// @file hf_types.h
/// Basic types, status codes and compile-time capacities of the holdfast core.
/// Portable C99: no heap, no OS, no I/O. Every capacity is a compile-time constant with a range
/// check, and every array in the core is sized by one of them.
#ifndef HF_TYPES_H
#define HF_TYPES_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifndef HF_REAL_IS_FLOAT
#define HF_REAL_IS_FLOAT 0
#endif

#if HF_REAL_IS_FLOAT
/// The core's real type: float (Cortex-M4F single-precision FPU, aarch64 build).
typedef float hf_real_t;
/// A real literal of the core's type: HF_R(0.5) is 0.5f in the float build.
#define HF_R(x) (x##f)
/// Machine epsilon of hf_real_t.
#define HF_REAL_EPS (1.1920929e-07f)
#else
/// The core's real type: double (host default).
typedef double hf_real_t;
#define HF_R(x)     (x)
#define HF_REAL_EPS (2.220446049250313e-16)
#endif

/// Status codes. HF_OK is zero, errors are negative. Step functions never return an error
/// mid-loop: they saturate, flag and count instead; only init/configure functions fail.
typedef enum {
    HF_OK = 0,
    HF_E_ARG = -1,           ///< a NULL pointer, a size out of range, a NaN where none is allowed
    HF_E_RANGE = -2,         ///< a value outside its physical range (negative max thrust, ...)
    HF_E_NOT_WALSH = -3,     ///< the configuration matrix has no Walsh structure T = Q W'
    HF_E_SINGULAR = -4,      ///< a matrix that must be inverted is singular (layout cannot act)
    HF_E_UNDERACTUATED = -5, ///< too many failures: the remaining thrusters cannot span the DOFs
    HF_E_CONFIG = -6,        ///< an inconsistent configuration (duplicate id, unknown type, ...)
    HF_E_CAPACITY = -7       ///< a compile-time capacity is exceeded
} hf_status_t;

/// Maximum number of physical thrusters on one vessel.
#ifndef HF_MAX_THRUSTERS
#define HF_MAX_THRUSTERS 16
#endif
#if HF_MAX_THRUSTERS < 1 || HF_MAX_THRUSTERS > 32
#error "HF_MAX_THRUSTERS must be in 1..32 (thruster sets are 32-bit masks)"
#endif

/// Degrees of freedom of the horizontal allocation problem: surge X, sway Y, yaw N.
#define HF_DOF 3

/// Maximum number of generalised thrusts (columns of T): an azimuth or a main propeller with
/// rudder contributes two (fx, fy), a tunnel or fixed thruster one.
#define HF_MAX_GEN (2 * HF_MAX_THRUSTERS)

/// A set of physical thrusters as a bit mask: bit i is thruster index i (into hf_vessel_t.thr,
/// not its id). Readiness, failures and power groups are thruster masks.
typedef uint32_t hf_thr_mask_t;

/// A set of columns of the configuration matrix T (generalised thrusts, hf_geometry.h) as a bit
/// mask: bit j is column j. An azimuth or main propeller owns two columns, a vertical thruster
/// none, so a thruster mask must be converted (hf_cfgmat_columns_of), never cast. 64 bits:
/// HF_MAX_GEN can reach 64.
typedef uint64_t hf_col_mask_t;

/// Older name of hf_thr_mask_t (a thruster mask), kept for code written against it.
typedef hf_thr_mask_t hf_mask_t;

/// Human-readable name of a status code (static string, never NULL).
const char *hf_status_str(hf_status_t st);

#ifdef __cplusplus
}
#endif
#endif
