// The holdfast LCM types: every generated C type round-trips encode/decode bit-exactly, rejects
// truncated and foreign buffers, has a fixed encoded size, and its encoder/decoder never call
// the heap (malloc/calloc/realloc are wrapped with -Wl,--wrap and counted).
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "hf_lcm_channels.h" /* compiled as C99 with the warning set */
#include "hf_types.h"

#include "holdfast_controller_status_t.h"
#include "holdfast_fault_injection_t.h"
#include "holdfast_ground_truth_t.h"
#include "holdfast_measurement_t.h"
#include "holdfast_setpoint_t.h"
#include "holdfast_thruster_command_t.h"
#include "holdfast_thruster_feedback_t.h"
#include "holdfast_waypoints_t.h"

// The firmware sizes its arrays by HF_MAX_THRUSTERS: the messages must match it.
#if HOLDFAST_THRUSTER_COMMAND_T_MAX_THRUSTERS != HF_MAX_THRUSTERS ||                               \
    HOLDFAST_THRUSTER_FEEDBACK_T_MAX_THRUSTERS != HF_MAX_THRUSTERS ||                              \
    HOLDFAST_GROUND_TRUTH_T_MAX_THRUSTERS != HF_MAX_THRUSTERS
#error "LCM MAX_THRUSTERS differs from HF_MAX_THRUSTERS"
#endif

// ---- heap counter (-Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc on this executable) ------
void *__real_malloc(size_t n);
void *__real_calloc(size_t n, size_t sz);
void *__real_realloc(void *p, size_t n);
void *__wrap_malloc(size_t n);
void *__wrap_calloc(size_t n, size_t sz);
void *__wrap_realloc(void *p, size_t n);
static unsigned g_heap_calls;
void *__wrap_malloc(size_t n)
{
    g_heap_calls++;
    return __real_malloc(n);
}
void *__wrap_calloc(size_t n, size_t sz)
{
    g_heap_calls++;
    return __real_calloc(n, sz);
}
void *__wrap_realloc(void *p, size_t n)
{
    g_heap_calls++;
    return __real_realloc(p, n);
}

static uint64_t g_rng = 0x9E3779B97F4A7C15u;
static void fill_random(void *p, size_t n)
{
    uint8_t *b = (uint8_t *)p;
    for (size_t i = 0; i < n; ++i) {
        g_rng ^= g_rng << 13;
        g_rng ^= g_rng >> 7;
        g_rng ^= g_rng << 17;
        b[i] = (uint8_t)(g_rng >> 24);
    }
}

#define HF_MAX_ENCODED 4096

// One test body per type: T is the generated type name without the _t suffix's prefix.
#define HF_LCM_TYPE_TEST(T)                                                                        \
    static void test_lcm_types__##T##_round_trips(void **state)                                    \
    {                                                                                              \
        (void)state;                                                                               \
        static uint8_t buf[HF_MAX_ENCODED], buf2[HF_MAX_ENCODED];                                  \
        holdfast_##T a, b, zero;                                                                   \
        memset(&zero, 0, sizeof zero);                                                             \
        const unsigned heap0 = g_heap_calls;                                                       \
        const int size0 = holdfast_##T##_encoded_size(&zero);                                      \
        assert_true(size0 > 8 && size0 <= HF_MAX_ENCODED);                                         \
        for (int trial = 0; trial < 50; ++trial) {                                                 \
            fill_random(&a, sizeof a);                                                             \
            memset(&b, 0, sizeof b);                                                               \
            /* fixed-size arrays only: the encoded size never depends on the content */            \
            const int size = holdfast_##T##_encoded_size(&a);                                      \
            assert_int_equal(size, size0);                                                         \
            assert_int_equal(holdfast_##T##_encode(buf, 0, size, &a), size);                       \
            assert_int_equal(holdfast_##T##_decode(buf, 0, size, &b), size);                       \
            assert_true(a.timestamp_us == b.timestamp_us);                                         \
            assert_int_equal(holdfast_##T##_encode(buf2, 0, size, &b), size);                      \
            assert_memory_equal(buf, buf2, (size_t)size);                                          \
            holdfast_##T##_decode_cleanup(&b);                                                     \
            /* a truncated buffer is refused */                                                    \
            memset(&b, 0, sizeof b);                                                               \
            assert_true(holdfast_##T##_decode(buf, 0, size - 1, &b) < 0);                          \
            /* so is a buffer of another type (fingerprint mismatch) */                            \
            buf[3] ^= 0x5a;                                                                        \
            assert_true(holdfast_##T##_decode(buf, 0, size, &b) < 0);                              \
        }                                                                                          \
        assert_int_equal(g_heap_calls, heap0);                                                     \
    }

HF_LCM_TYPE_TEST(controller_status_t)
HF_LCM_TYPE_TEST(fault_injection_t)
HF_LCM_TYPE_TEST(ground_truth_t)
HF_LCM_TYPE_TEST(measurement_t)
HF_LCM_TYPE_TEST(setpoint_t)
HF_LCM_TYPE_TEST(thruster_command_t)
HF_LCM_TYPE_TEST(thruster_feedback_t)
HF_LCM_TYPE_TEST(waypoints_t)

// The heap counter itself works: copy() of a generated type does allocate, and is seen.
static void test_lcm_types__heap_counter_sees_allocation(void **state)
{
    (void)state;
    holdfast_measurement_t m;
    memset(&m, 0, sizeof m);
    const unsigned heap0 = g_heap_calls;
    holdfast_measurement_t *c = holdfast_measurement_t_copy(&m);
    assert_non_null(c);
    assert_true(g_heap_calls > heap0);
    holdfast_measurement_t_destroy(c);
}

// Every message begins with int64_t timestamp_us: its 8 bytes follow the 8-byte fingerprint.
static void test_lcm_types__timestamp_is_first_field(void **state)
{
    (void)state;
    uint8_t buf[HF_MAX_ENCODED];
    holdfast_thruster_command_t c;
    memset(&c, 0, sizeof c);
    c.timestamp_us = 0x0102030405060708;
    assert_true(holdfast_thruster_command_t_encode(buf, 0, sizeof buf, &c) > 16);
    const uint8_t be[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    assert_memory_equal(buf + 8, be, 8);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lcm_types__controller_status_t_round_trips),
        cmocka_unit_test(test_lcm_types__fault_injection_t_round_trips),
        cmocka_unit_test(test_lcm_types__ground_truth_t_round_trips),
        cmocka_unit_test(test_lcm_types__measurement_t_round_trips),
        cmocka_unit_test(test_lcm_types__setpoint_t_round_trips),
        cmocka_unit_test(test_lcm_types__thruster_command_t_round_trips),
        cmocka_unit_test(test_lcm_types__thruster_feedback_t_round_trips),
        cmocka_unit_test(test_lcm_types__waypoints_t_round_trips),
        cmocka_unit_test(test_lcm_types__heap_counter_sees_allocation),
        cmocka_unit_test(test_lcm_types__timestamp_is_first_field),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
