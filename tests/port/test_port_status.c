/// @file test_port_status.c
/// hf_port_status_t: the codes shared with the core keep the core's values, the port-only codes
/// are distinct and below every core code, every code has its own text, and the former TOML
/// names are aliases of the port codes (one status type, no second numbering).
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "hf_port_status.h"
#include "hf_toml.h"

static const hf_status_t k_core[] = {HF_OK,         HF_E_ARG,           HF_E_RANGE,  HF_E_NOT_WALSH,
                                     HF_E_SINGULAR, HF_E_UNDERACTUATED, HF_E_CONFIG, HF_E_CAPACITY};
static const hf_port_status_t k_port_only[] = {HF_PORT_E_IO, HF_PORT_E_NOMEM, HF_PORT_E_SYNTAX,
                                               HF_PORT_E_MISSING, HF_PORT_E_TYPE};
#define N_CORE      (sizeof k_core / sizeof k_core[0])
#define N_PORT_ONLY (sizeof k_port_only / sizeof k_port_only[0])

static void test_port_status__core_codes_pass_through_unchanged(void **state)
{
    (void)state;
    for (size_t i = 0; i < N_CORE; ++i) {
        const hf_port_status_t p = hf_port_status_from_core(k_core[i]);
        assert_int_equal((int)p, (int)k_core[i]);
        assert_string_equal(hf_port_status_str(p), hf_status_str(k_core[i]));
    }
    assert_int_equal(HF_PORT_OK, 0);
    assert_int_equal(HF_PORT_E_ARG, HF_E_ARG);
    assert_int_equal(HF_PORT_E_RANGE, HF_E_RANGE);
    assert_int_equal(HF_PORT_E_UNDERACTUATED, HF_E_UNDERACTUATED);
    assert_int_equal(HF_PORT_E_CONFIG, HF_E_CONFIG);
    assert_int_equal(HF_PORT_E_CAPACITY, HF_E_CAPACITY);
}

static void test_port_status__port_codes_are_distinct_negative_and_named(void **state)
{
    (void)state;
    for (size_t i = 0; i < N_PORT_ONLY; ++i) {
        assert_true(k_port_only[i] < 0);
        for (size_t k = 0; k < N_CORE; ++k) {
            assert_true((int)k_port_only[i] < (int)k_core[k]);
        }
        for (size_t j = 0; j < i; ++j) {
            assert_int_not_equal(k_port_only[i], k_port_only[j]);
            assert_string_not_equal(hf_port_status_str(k_port_only[i]),
                                    hf_port_status_str(k_port_only[j]));
        }
        const char *s = hf_port_status_str(k_port_only[i]);
        assert_string_not_equal(s, "unknown status");
        for (size_t k = 0; k < N_CORE; ++k) {
            assert_string_not_equal(s, hf_status_str(k_core[k]));
        }
    }
    /* An unreadable file is not an argument error. */
    assert_int_not_equal(HF_PORT_E_IO, HF_PORT_E_ARG);
    assert_string_equal(hf_port_status_str((hf_port_status_t)-1000), "unknown status");
    assert_int_equal(hf_port_status_from_core((hf_status_t)-1000), HF_PORT_E_ARG);
}

static void test_port_status__former_toml_names_are_the_port_codes(void **state)
{
    (void)state;
    assert_int_equal(HF_TOML_OK, HF_PORT_OK);
    assert_int_equal(HF_TOML_E_SYNTAX, HF_PORT_E_SYNTAX);
    assert_int_equal(HF_TOML_E_IO, HF_PORT_E_IO);
    assert_int_equal(HF_TOML_E_CAPACITY, HF_PORT_E_CAPACITY);
    assert_int_equal(HF_TOML_E_MISSING, HF_PORT_E_MISSING);
    assert_int_equal(HF_TOML_E_TYPE, HF_PORT_E_TYPE);
    assert_int_equal(HF_TOML_E_ARG, HF_PORT_E_ARG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_port_status__core_codes_pass_through_unchanged),
        cmocka_unit_test(test_port_status__port_codes_are_distinct_negative_and_named),
        cmocka_unit_test(test_port_status__former_toml_names_are_the_port_codes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
