/// @file hf_math.h
/// Type-generic math wrappers over <math.h> for hf_real_t, so one source builds in float and in
/// double without promotion warnings. All are static inline; they add no code of their own.
#ifndef HF_MATH_H
#define HF_MATH_H

#include <math.h>
#include "hf_types.h"

#define HF_PI     HF_R(3.14159265358979323846)
#define HF_TWO_PI HF_R(6.28318530717958647692)

#if HF_REAL_IS_FLOAT
static inline hf_real_t hf_sqrt(hf_real_t x)
{
    return sqrtf(x);
}
static inline hf_real_t hf_fabs(hf_real_t x)
{
    return fabsf(x);
}
static inline hf_real_t hf_sin(hf_real_t x)
{
    return sinf(x);
}
static inline hf_real_t hf_cos(hf_real_t x)
{
    return cosf(x);
}
static inline hf_real_t hf_atan2(hf_real_t y, hf_real_t x)
{
    return atan2f(y, x);
}
static inline hf_real_t hf_floor(hf_real_t x)
{
    return floorf(x);
}
static inline hf_real_t hf_exp(hf_real_t x)
{
    return expf(x);
}
static inline hf_real_t hf_fmod(hf_real_t x, hf_real_t y)
{
    return fmodf(x, y);
}
#else
static inline hf_real_t hf_sqrt(hf_real_t x)
{
    return sqrt(x);
}
static inline hf_real_t hf_fabs(hf_real_t x)
{
    return fabs(x);
}
static inline hf_real_t hf_sin(hf_real_t x)
{
    return sin(x);
}
static inline hf_real_t hf_cos(hf_real_t x)
{
    return cos(x);
}
static inline hf_real_t hf_atan2(hf_real_t y, hf_real_t x)
{
    return atan2(y, x);
}
static inline hf_real_t hf_floor(hf_real_t x)
{
    return floor(x);
}
static inline hf_real_t hf_exp(hf_real_t x)
{
    return exp(x);
}
static inline hf_real_t hf_fmod(hf_real_t x, hf_real_t y)
{
    return fmod(x, y);
}
#endif

/// True when x is neither NaN nor infinite. Works under -ffast-math-free builds only (the core
/// is never built with -ffinite-math-only).
static inline bool hf_isfinite(hf_real_t x)
{
    return isfinite(x) != 0;
}

static inline hf_real_t hf_min(hf_real_t a, hf_real_t b)
{
    return a < b ? a : b;
}
static inline hf_real_t hf_max(hf_real_t a, hf_real_t b)
{
    return a > b ? a : b;
}

/// Clamp x into [lo, hi]; a NaN x gives lo (so a NaN never passes through a clamp).
static inline hf_real_t hf_clamp(hf_real_t x, hf_real_t lo, hf_real_t hi)
{
    if (!(x >= lo)) {
        return lo;
    }
    return x > hi ? hi : x;
}

/// Wrap an angle to [-pi, pi).
static inline hf_real_t hf_wrap_pi(hf_real_t a)
{
    hf_real_t w = hf_fmod(a + HF_PI, HF_TWO_PI);
    if (w < HF_R(0.0)) {
        w += HF_TWO_PI;
    }
    return w - HF_PI;
}

#endif
