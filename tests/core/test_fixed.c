/// @file test_fixed.c
/// Q31/Q15 helpers of hf_fixed.h against exact or double references: saturating add, sub,
/// neg, abs, mul and shifts at the edges and over 100k random pairs (xorshift), portable
/// arithmetic shifts, conversions (rounding, saturation, NaN, round trips).
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>

#include "hf_fixed.h"

static uint64_t g_rng = 0x243F6A8885A308D3ULL;
static uint64_t xorshift64(void)
{
    g_rng ^= g_rng << 13;
    g_rng ^= g_rng >> 7;
    g_rng ^= g_rng << 17;
    return g_rng;
}
static int32_t rand_i32(void)
{
    /* Mix full-range values with values near the edges and near zero. */
    const uint64_t r = xorshift64();
    const int32_t x = (int32_t)(uint32_t)(r >> 32);
    switch (r & 3U) {
    case 0:
        return x;
    case 1:
        return (int32_t)(INT32_MAX - (int32_t)(r >> 60)); /* near +1 */
    case 2:
        return (int32_t)(INT32_MIN + (int32_t)(r >> 60)); /* near -1 */
    default:
        return x / 65536;
    }
}

static int64_t clamp64(int64_t x, int64_t lo, int64_t hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

static void test_fixed__q31_add_sub_neg_abs_saturate_never_wrap(void **state)
{
    (void)state;
    assert_int_equal(hf_q31_add_sat(HF_Q31_MAX, 1), HF_Q31_MAX);
    assert_int_equal(hf_q31_add_sat(HF_Q31_MAX, HF_Q31_MAX), HF_Q31_MAX);
    assert_int_equal(hf_q31_add_sat(HF_Q31_MIN, -1), HF_Q31_MIN);
    assert_int_equal(hf_q31_add_sat(HF_Q31_MIN, HF_Q31_MIN), HF_Q31_MIN);
    assert_int_equal(hf_q31_add_sat(HF_Q31_MAX, HF_Q31_MIN), -1);
    assert_int_equal(hf_q31_sub_sat(HF_Q31_MIN, 1), HF_Q31_MIN);
    assert_int_equal(hf_q31_sub_sat(0, HF_Q31_MIN), HF_Q31_MAX);
    assert_int_equal(hf_q31_sub_sat(HF_Q31_MAX, HF_Q31_MIN), HF_Q31_MAX);
    assert_int_equal(hf_q31_neg_sat(HF_Q31_MIN), HF_Q31_MAX);
    assert_int_equal(hf_q31_neg_sat(HF_Q31_MAX), -HF_Q31_MAX);
    assert_int_equal(hf_q31_abs_sat(HF_Q31_MIN), HF_Q31_MAX);
    assert_int_equal(hf_q31_abs_sat(-5), 5);
    for (uint32_t k = 0; k < 100000; ++k) {
        const int32_t a = rand_i32(), b = rand_i32();
        assert_int_equal(hf_q31_add_sat(a, b), clamp64((int64_t)a + b, INT32_MIN, INT32_MAX));
        assert_int_equal(hf_q31_sub_sat(a, b), clamp64((int64_t)a - b, INT32_MIN, INT32_MAX));
        assert_int_equal(hf_q31_neg_sat(a), clamp64(-(int64_t)a, INT32_MIN, INT32_MAX));
        assert_int_equal(hf_q31_clamp(a, -1000, 1000), clamp64(a, -1000, 1000));
    }
}

static void test_fixed__q31_mul_rounds_to_half_lsb_and_saturates_minus_one_squared(void **state)
{
    (void)state;
    assert_int_equal(hf_q31_mul(HF_Q31_MIN, HF_Q31_MIN), HF_Q31_MAX); /* (-1)(-1) = 1 -> max */
    assert_int_equal(hf_q31_mul(HF_Q31_MIN, HF_Q31_MAX), -HF_Q31_MAX);
    assert_int_equal(hf_q31_mul(1 << 30, 1 << 30), 1 << 29); /* 0.5 * 0.5 */
    assert_int_equal(hf_q31_mul(-(1 << 30), 1 << 30), -(1 << 29));
    assert_int_equal(hf_q31_mul(1, 1 << 30), 1);  /* 0.5 LSB rounds up */
    assert_int_equal(hf_q31_mul(-1, 1 << 30), 0); /* -0.5 LSB rounds up to 0 */
    for (uint32_t k = 0; k < 100000; ++k) {
        const int32_t a = rand_i32(), b = rand_i32();
        /* double product: relative error 2^-53 of <= 2^62, i.e. < 2^-21 LSB after / 2^31 */
        const double ref = fmin((double)a * (double)b / 2147483648.0, 2147483647.0);
        assert_true(fabs((double)hf_q31_mul(a, b) - ref) <= 0.5 + 1e-5);
    }
}

static void test_fixed__shifts_are_floor_and_round_and_saturate(void **state)
{
    (void)state;
    assert_int_equal(hf_asr64(-1, 1), -1);
    assert_int_equal(hf_asr64(-3, 1), -2);
    assert_int_equal(hf_asr64(INT64_MIN, 63), -1);
    assert_int_equal(hf_asr64(5, 1), 2);
    assert_int_equal(hf_rshr64(-3, 1), -1); /* -1.5 -> -1 (half up) */
    assert_int_equal(hf_rshr64(3, 1), 2);   /* 1.5 -> 2 */
    assert_int_equal(hf_q31_shl_sat(1 << 29, 2), HF_Q31_MAX);
    assert_int_equal(hf_q31_shl_sat(-(1 << 29), 2), HF_Q31_MIN);
    assert_int_equal(hf_q31_shl_sat(-(1 << 29) - 1, 2), HF_Q31_MIN);
    assert_int_equal(hf_q31_shl_sat(-3, 31), HF_Q31_MIN);
    assert_int_equal(hf_q31_shr_round(HF_Q31_MAX, 1), 1 << 30); /* no overflow of the add */
    assert_int_equal(hf_q31_shr_round(HF_Q31_MIN, 31), -1);
    assert_int_equal(hf_q31_shr_round(HF_Q31_MAX, 31), 1);
    assert_int_equal(hf_q31_shr_round(-3, 1), -1); /* -1.5 -> -1 (half up) */
    assert_int_equal(hf_asr32(HF_Q31_MIN, 31), -1);
    for (uint32_t k = 0; k < 100000; ++k) {
        const int32_t a = rand_i32();
        const uint32_t s = 1U + (uint32_t)(xorshift64() % 31U);
        assert_int_equal(hf_asr64(a, s), (int64_t)floor((double)a / ldexp(1.0, (int)s)));
        assert_int_equal(hf_asr32(a, s), (int64_t)floor((double)a / ldexp(1.0, (int)s)));
        assert_int_equal(hf_q31_shr_round(a, s),
                         (int64_t)floor((double)a / ldexp(1.0, (int)s) + 0.5));
        assert_int_equal(hf_q31_shl_sat(a, s - 1U),
                         clamp64((int64_t)a * ((int64_t)1 << (s - 1U)), INT32_MIN, INT32_MAX));
    }
}

static void test_fixed__conversions_round_saturate_and_map_nan_to_zero(void **state)
{
    (void)state;
    assert_int_equal(hf_q31_from_f64(0.5), 1 << 30);
    assert_int_equal(hf_q31_from_f64(-1.0), HF_Q31_MIN);
    assert_int_equal(hf_q31_from_f64(1.0), HF_Q31_MAX);
    assert_int_equal(hf_q31_from_f64(7.0), HF_Q31_MAX);
    assert_int_equal(hf_q31_from_f64(-7.0), HF_Q31_MIN);
    assert_int_equal(hf_q31_from_f64((double)INFINITY), HF_Q31_MAX);
    assert_int_equal(hf_q31_from_f64(-(double)INFINITY), HF_Q31_MIN);
    assert_int_equal(hf_q31_from_f64((double)NAN), 0);
    assert_int_equal(hf_q31_from_f64(1.5 / 2147483648.0), 2); /* half away from zero */
    assert_int_equal(hf_q31_from_f64(-1.5 / 2147483648.0), -2);
    assert_int_equal(hf_q31_from_f32(0.25f), 1 << 29);
    assert_int_equal(hf_q31_from_f32(1.0f), HF_Q31_MAX);
    assert_int_equal(hf_q31_from_f32(-1.0f), HF_Q31_MIN);
    assert_int_equal(hf_q31_from_f32(NAN), 0);
    assert_int_equal(hf_q31_from_f32(-INFINITY), HF_Q31_MIN);
    assert_true(hf_q31_to_f64(HF_Q31_MIN) == -1.0);
    assert_true(hf_q31_to_f32(1 << 30) == 0.5f);
    assert_int_equal(hf_q15_from_q31(HF_Q31_MAX), HF_Q15_MAX); /* rounds to 32768 -> sat */
    assert_int_equal(hf_q15_from_q31(HF_Q31_MIN), HF_Q15_MIN);
    assert_int_equal(hf_q15_from_q31(1 << 15), 1); /* half up */
    assert_int_equal(hf_q31_from_q15(HF_Q15_MIN), HF_Q31_MIN);
    assert_int_equal(hf_q15_from_f64(2.0), HF_Q15_MAX);
    assert_int_equal(hf_q15_from_f64(-0.5), -16384);
    assert_int_equal(hf_q15_from_f64((double)NAN), 0);
    assert_true(hf_q15_to_f64(HF_Q15_MIN) == -1.0);
    for (uint32_t k = 0; k < 100000; ++k) {
        const int32_t a = rand_i32();
        assert_int_equal(hf_q31_from_f64(hf_q31_to_f64(a)), a); /* exact round trip */
        const q15_t b = (q15_t)(a >> 16);
        assert_int_equal(hf_q15_from_f64(hf_q15_to_f64(b)), b);
        assert_int_equal(hf_q15_from_q31(hf_q31_from_q15(b)), b);
        /* float: 24 significant bits -> within 2^-24 relative */
        const q31_t c = hf_q31_from_f32(hf_q31_to_f32(a));
        assert_true(fabs((double)c - (double)a) <= fabs((double)a) * 6e-8 + 1.0);
        assert_int_equal(hf_q31_from_real(hf_q31_to_real(a >> 8)), a >> 8);
    }
}

static void test_fixed__q15_arithmetic_saturates(void **state)
{
    (void)state;
    assert_int_equal(hf_q15_add_sat(HF_Q15_MAX, 1), HF_Q15_MAX);
    assert_int_equal(hf_q15_add_sat(HF_Q15_MIN, HF_Q15_MIN), HF_Q15_MIN);
    assert_int_equal(hf_q15_sub_sat(HF_Q15_MIN, 1), HF_Q15_MIN);
    assert_int_equal(hf_q15_sub_sat(0, HF_Q15_MIN), HF_Q15_MAX);
    assert_int_equal(hf_q15_mul(HF_Q15_MIN, HF_Q15_MIN), HF_Q15_MAX);
    assert_int_equal(hf_q15_mul(16384, 16384), 8192);
    for (uint32_t k = 0; k < 100000; ++k) {
        const int16_t a = (int16_t)(rand_i32() >> 16), b = (int16_t)(rand_i32() >> 16);
        assert_int_equal(hf_q15_add_sat(a, b), clamp64((int64_t)a + b, INT16_MIN, INT16_MAX));
        assert_int_equal(hf_q15_sub_sat(a, b), clamp64((int64_t)a - b, INT16_MIN, INT16_MAX));
        assert_int_equal(
            hf_q15_mul(a, b),
            clamp64((int64_t)floor((double)a * (double)b / 32768.0 + 0.5), INT16_MIN, INT16_MAX));
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fixed__q31_add_sub_neg_abs_saturate_never_wrap),
        cmocka_unit_test(test_fixed__q31_mul_rounds_to_half_lsb_and_saturates_minus_one_squared),
        cmocka_unit_test(test_fixed__shifts_are_floor_and_round_and_saturate),
        cmocka_unit_test(test_fixed__conversions_round_saturate_and_map_nan_to_zero),
        cmocka_unit_test(test_fixed__q15_arithmetic_saturates),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
