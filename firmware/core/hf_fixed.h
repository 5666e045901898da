/// @file hf_fixed.h
/// Q-format fixed-point types, conversions and saturating arithmetic (CMSIS-DSP style), all
/// static inline. Conventions for every function here:
///  - q31_t holds a value in [-1, 1) as x / 2^31; q15_t as x / 2^15.
///  - Results that do not fit saturate to the type's range (never wrap). No function relies on
///    signed overflow: wide intermediates are int64_t (int32_t for q15), and right shifts of
///    negative values are written so that they do not depend on implementation-defined
///    behaviour (hf_asr64). Left shifts are multiplications by 2^s in a type wide enough.
///  - Conversions from real: round to nearest (half away from zero), saturate, NaN -> 0.
#ifndef HF_FIXED_H
#define HF_FIXED_H

#include "hf_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Q31: value = x / 2^31, range [-1, 1 - 2^-31].
typedef int32_t q31_t;
/// Q15: value = x / 2^15, range [-1, 1 - 2^-15].
typedef int16_t q15_t;

/// Largest Q31 value, 1 - 2^-31.
#define HF_Q31_MAX ((q31_t)INT32_MAX)
/// Smallest Q31 value, -1.
#define HF_Q31_MIN ((q31_t)INT32_MIN)
/// Largest Q15 value, 1 - 2^-15.
#define HF_Q15_MAX ((q15_t)INT16_MAX)
/// Smallest Q15 value, -1.
#define HF_Q15_MIN ((q15_t)INT16_MIN)

/// Arithmetic shift right of a signed 64-bit value: floor(x / 2^s), s in 0..63. Portable:
/// for x < 0 it shifts ~x, which is non-negative (C99 6.5.7: the shift of a non-negative signed
/// value is its quotient by 2^s, fully defined); gcc and clang compile it to one asr.
static inline int64_t hf_asr64(int64_t x, uint32_t s)
{
    // cppcheck-suppress shiftTooManyBitsSigned ; ~x and x are non-negative where shifted
    return x < 0 ? ~((~x) >> s) : x >> s;
}

/// Arithmetic shift right of a signed 32-bit value: floor(x / 2^s), s in 0..31 (as hf_asr64).
static inline int32_t hf_asr32(int32_t x, uint32_t s)
{
    // cppcheck-suppress shiftTooManyBitsSigned ; ~x and x are non-negative where shifted
    return x < 0 ? ~((~x) >> s) : x >> s;
}

/// Rounding shift right: round(x / 2^s), halves rounded up (towards +inf), s in 1..62.
/// |x| must be below 2^62 (no overflow of the rounding add).
static inline int64_t hf_rshr64(int64_t x, uint32_t s)
{
    return hf_asr64(x + ((int64_t)1 << (s - 1U)), s);
}

/// Saturate a 64-bit integer to Q31.
static inline q31_t hf_sat_q31(int64_t x)
{
    if (x > (int64_t)INT32_MAX) {
        return HF_Q31_MAX;
    }
    if (x < (int64_t)INT32_MIN) {
        return HF_Q31_MIN;
    }
    return (q31_t)x;
}

/// Saturate a 32-bit integer to Q15.
static inline q15_t hf_sat_q15(int32_t x)
{
    if (x > (int32_t)INT16_MAX) {
        return HF_Q15_MAX;
    }
    if (x < (int32_t)INT16_MIN) {
        return HF_Q15_MIN;
    }
    return (q15_t)x;
}

/// a + b, saturating. Q31 in, Q31 out, 64-bit intermediate.
static inline q31_t hf_q31_add_sat(q31_t a, q31_t b)
{
    return hf_sat_q31((int64_t)a + (int64_t)b);
}

/// a - b, saturating.
static inline q31_t hf_q31_sub_sat(q31_t a, q31_t b)
{
    return hf_sat_q31((int64_t)a - (int64_t)b);
}

/// -a, saturating (-(-1) gives HF_Q31_MAX).
static inline q31_t hf_q31_neg_sat(q31_t a)
{
    return hf_sat_q31(-(int64_t)a);
}

/// |a|, saturating.
static inline q31_t hf_q31_abs_sat(q31_t a)
{
    return a < 0 ? hf_q31_neg_sat(a) : a;
}

/// a * b in Q31: 64-bit product (Q62), rounded to Q31, saturated (only -1 * -1 saturates).
static inline q31_t hf_q31_mul(q31_t a, q31_t b)
{
    return hf_sat_q31(hf_rshr64((int64_t)a * (int64_t)b, 31U));
}

/// a * 2^s, saturating, s in 0..31, in 32-bit arithmetic: values beyond the range that fits
/// saturate first, the others are multiplied by 2^s, which then cannot overflow.
static inline q31_t hf_q31_shl_sat(q31_t a, uint32_t s)
{
    if (s >= 31U) {
        return a > 0 ? HF_Q31_MAX : (a < 0 ? HF_Q31_MIN : 0);
    }
    const int32_t hi = INT32_MAX >> s;
    if (a > hi) {
        return HF_Q31_MAX;
    }
    if (a < -hi - 1) {
        return HF_Q31_MIN;
    }
    return a * ((int32_t)1 << s);
}

/// round(a / 2^s), halves up, s in 1..31, in 32-bit arithmetic: floor(a / 2^s) plus bit s-1
/// of a (the remainder is >= half exactly when that bit is set). Never overflows: the floor is
/// below 2^(31-s), so adding 1 fits.
static inline q31_t hf_q31_shr_round(q31_t a, uint32_t s)
{
    return hf_asr32(a, s) + (hf_asr32(a, s - 1U) & 1);
}

/// Clamp a into [lo, hi] (lo <= hi).
static inline q31_t hf_q31_clamp(q31_t a, q31_t lo, q31_t hi)
{
    return a < lo ? lo : (a > hi ? hi : a);
}

/// double -> Q31: round(x 2^31), saturated to [HF_Q31_MIN, HF_Q31_MAX], NaN -> 0.
/// x is compared with the bounds before it is scaled (x 2^31 >= 2^31 - 1 exactly when
/// x >= 1 - 2^-31, as the scaling by 2^31 is exact), so that no product can overflow.
static inline q31_t hf_q31_from_f64(double x)
{
    if (!(x == x)) {
        return 0;
    }
    if (x >= 2147483647.0 / 2147483648.0) {
        return HF_Q31_MAX;
    }
    if (x <= -1.0) {
        return HF_Q31_MIN;
    }
    const double y = x * 2147483648.0;
    return (q31_t)(int64_t)(y >= 0.0 ? y + 0.5 : y - 0.5);
}

/// float -> Q31: as hf_q31_from_f64 (a float has 24 significant bits: the 7 low bits of the
/// result are then zero unless |x| < 2^-7).
static inline q31_t hf_q31_from_f32(float x)
{
    if (!(x == x)) {
        return 0;
    }
    if (x >= 1.0f) {
        return HF_Q31_MAX;
    }
    if (x <= -1.0f) {
        return HF_Q31_MIN;
    }
    const float y = x * 2147483648.0f;
    return (q31_t)(int64_t)(y >= 0.0f ? y + 0.5f : y - 0.5f);
}

/// Q31 -> double, exact.
static inline double hf_q31_to_f64(q31_t a)
{
    return (double)a * (1.0 / 2147483648.0);
}

/// Q31 -> float, rounded to 24 bits.
static inline float hf_q31_to_f32(q31_t a)
{
    return (float)a * (1.0f / 2147483648.0f);
}

/// hf_real_t -> Q31 (hf_q31_from_f32 or hf_q31_from_f64).
static inline q31_t hf_q31_from_real(hf_real_t x)
{
#if HF_REAL_IS_FLOAT
    return hf_q31_from_f32(x);
#else
    return hf_q31_from_f64(x);
#endif
}

/// Q31 -> hf_real_t.
static inline hf_real_t hf_q31_to_real(q31_t a)
{
#if HF_REAL_IS_FLOAT
    return hf_q31_to_f32(a);
#else
    return hf_q31_to_f64(a);
#endif
}

/// a + b in Q15, saturating (32-bit intermediate).
static inline q15_t hf_q15_add_sat(q15_t a, q15_t b)
{
    return hf_sat_q15((int32_t)a + (int32_t)b);
}

/// a - b in Q15, saturating.
static inline q15_t hf_q15_sub_sat(q15_t a, q15_t b)
{
    return hf_sat_q15((int32_t)a - (int32_t)b);
}

/// a * b in Q15: 32-bit product (Q30), rounded to Q15, saturated (only -1 * -1 saturates).
static inline q15_t hf_q15_mul(q15_t a, q15_t b)
{
    return hf_sat_q15((int32_t)hf_rshr64((int64_t)a * (int64_t)b, 15U));
}

/// Q31 -> Q15: round(a / 2^16), saturated (only values within half an LSB of +1).
static inline q15_t hf_q15_from_q31(q31_t a)
{
    return hf_sat_q15((int32_t)hf_rshr64((int64_t)a, 16U));
}

/// Q15 -> Q31, exact.
static inline q31_t hf_q31_from_q15(q15_t a)
{
    return (q31_t)a * 65536;
}

/// double -> Q15: round(x 2^15), saturated, NaN -> 0.
/// (The bounds are compared before the scaling, as in hf_q31_from_f64.)
static inline q15_t hf_q15_from_f64(double x)
{
    if (!(x == x)) {
        return 0;
    }
    if (x >= 32767.0 / 32768.0) {
        return HF_Q15_MAX;
    }
    if (x <= -1.0) {
        return HF_Q15_MIN;
    }
    const double y = x * 32768.0;
    return (q15_t)(int32_t)(y >= 0.0 ? y + 0.5 : y - 0.5);
}

/// Q15 -> double, exact.
static inline double hf_q15_to_f64(q15_t a)
{
    return (double)a * (1.0 / 32768.0);
}

#ifdef __cplusplus
}
#endif
#endif
