/// @file hf_pid_q.h
/// Fixed-point build of the PD + windowed anti-windup integral of hf_pid.h ([DP-tanker] eq. 16;
/// also the CLASSIC eq. 15 and PD modes), integer arithmetic only in the step. The real-typed
/// hf_pid is its reference (tests/core/test_pid_q.c compares them over tables of values).
///
/// Scaling (per axis a, full scales chosen by the caller at init, SI units):
///  - input  e_q     : Q15, e     = e_q     / 2^15 * e_fs[a]      (m or rad)
///  - input  e_dot_q : Q15, e_dot = e_dot_q / 2^15 * e_dot_fs[a]  (m/s or rad/s)
///  - output tau_q31 : Q31, tau   = tau_q31 / 2^31 * tau_fs[a]    (N or N m); tau_q15 = the same
///                     rounded to Q15. The full scale is the clamp: |tau| <= tau_fs (saturate).
///  - state  F_I     : Q31 of tau_fs, clamped to +-fi_max (fi_max <= tau_fs).
///  - gains: each dimensionless gain g (kp e_fs / tau_fs, kd e_dot_fs / tau_fs, and
///    (ki / ti) dt e_fs / tau_fs for the integral per sample) is held as a normalised Q31
///    mantissa G in [2^30, 2^31) and an exponent s, g = G 2^(s - 31). A term is the 64-bit
///    product e_q G (|.| < 2^46), shifted right with rounding by 15 - s into Q31. Allowed:
///    -31 <= s <= 15 (|g| < 2^15: larger means one LSB of error saturates the output; smaller
///    than 2^-32 is treated as zero). Gain resolution: 2^-31 relative (2^-24 in the float
///    build, where the init arithmetic is float).
///  - window sum: int64 sum of e_q over the window (<= 65535 ticks), the increment at the edge
///    is G_i S >> (15 - s_i) (|G_i S| < 2^62), so the staircase of eq. 16 is exact up to one
///    rounding per window.
/// Overflow: every sum is formed in int64 and saturated to Q31 (never wraps); the output is
/// saturated to Q15 / Q31 full scale. No signed overflow is relied upon (hf_fixed.h helpers).
#ifndef HF_PID_Q_H
#define HF_PID_Q_H

#include "hf_fixed.h"
#include "hf_pid.h"
#include "hf_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Largest window in ticks (keeps the window sum within 2^31).
#define HF_PID_Q_MAX_WINDOW 65535U

/// Configuration: the real-valued PID configuration plus the full scales.
typedef struct {
    hf_pid_config_t pid;                 ///< gains, dt, ti, fi_max, mode (tau_max is ignored:
                                         ///< the clamp is tau_fs)
    hf_real_t e_fs[HF_PID_MAX_AXES];     ///< error full scale, m or rad (> 0)
    hf_real_t e_dot_fs[HF_PID_MAX_AXES]; ///< rate full scale, m/s or rad/s (> 0)
    hf_real_t tau_fs[HF_PID_MAX_AXES];   ///< output full scale and clamp, N or N m (> 0)
} hf_pid_q_config_t;

/// A gain as normalised Q31 mantissa and exponent: g = mant 2^(exp - 31).
typedef struct {
    q31_t mant;
    int32_t exp;
} hf_pid_q_gain_t;

/// One tick's input (Q15).
typedef struct {
    q15_t e[HF_PID_MAX_AXES];
    q15_t e_dot[HF_PID_MAX_AXES];
    int8_t sat_dir[HF_PID_MAX_AXES]; ///< as hf_pid_input_t
} hf_pid_q_input_t;

/// One tick's output.
typedef struct {
    q31_t tau_q31[HF_PID_MAX_AXES]; ///< Q31 of tau_fs
    q15_t tau_q15[HF_PID_MAX_AXES]; ///< Q15 of tau_fs (rounded tau_q31)
    q31_t f_i[HF_PID_MAX_AXES];     ///< F_I, Q31 of tau_fs
    bool window_edge;
} hf_pid_q_output_t;

/// State (caller-owned).
typedef struct {
    uint32_t n_axes;
    hf_pid_mode_t mode;
    uint32_t window_ticks, tick_in_window;
    hf_pid_q_gain_t kp[HF_PID_MAX_AXES], kd[HF_PID_MAX_AXES], ki[HF_PID_MAX_AXES];
    q31_t fi_max[HF_PID_MAX_AXES];
    int64_t win_sum[HF_PID_MAX_AXES]; ///< sum of e_q over the current window
    q31_t f_i[HF_PID_MAX_AXES];
    uint32_t n_sat_held;
    uint32_t n_windows;
} hf_pid_q_t;

/// Validate as hf_pid_init (HF_E_ARG / HF_E_RANGE), plus: full scales > 0 and finite,
/// fi_max <= tau_fs, every gain within the allowed exponent range (HF_E_RANGE), window
/// <= HF_PID_Q_MAX_WINDOW ticks (HF_E_CAPACITY). Real arithmetic here only.
hf_status_t hf_pid_q_init(hf_pid_q_t *self, const hf_pid_q_config_t *cfg);

/// Zero F_I, the window and the counters.
void hf_pid_q_reset(hf_pid_q_t *self);

/// One tick, integers only. Never fails; saturates. Cost: per axis three 32x32->64 multiplies,
/// shifts and adds (plus one multiply at a window edge).
void hf_pid_q_step(hf_pid_q_t *self, const hf_pid_q_input_t *in, hf_pid_q_output_t *out);

#ifdef __cplusplus
}
#endif
#endif
