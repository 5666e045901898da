/// @file test_toml.c
/// hf_toml against Python's tomllib (tests/ref/hf_toml_ref.h, from tests/ref/gen_toml_ref.py):
/// every value of the good fixtures, the line and message of every bad fixture, plus lookups,
/// capacities and a mutation property test (never a crash, always a file:line message).
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "hf_toml.h"
#include "hf_toml_ref.h"

#define FIXTURES HF_SOURCE_DIR "/tests/port/toml/"

static hf_toml_doc_t g_doc;
static char g_err[512];

static int32_t ref_table(const hf_toml_doc_t *doc, const hf_toml_ref_entry_t *r)
{
    return r->aot < 0 ? hf_toml_table(doc, r->table)
                      : hf_toml_aot_at(doc, r->table, (uint32_t)r->aot);
}

static void check_num(double got, int kind, double want)
{
    switch (kind) {
    case 1:
        assert_true(isinf(got) && got > 0.0);
        break;
    case 2:
        assert_true(isinf(got) && got < 0.0);
        break;
    case 3:
        assert_true(isnan(got));
        break;
    default:
        /* strtod and the C compiler's literal are both correctly rounded: exact equality,
         * including the sign of zero. */
        assert_true(got == want);
        assert_int_equal(signbit(got) != 0, signbit(want) != 0);
        break;
    }
}

static void test_toml__good_fixtures_match_tomllib(void **state)
{
    (void)state;
    for (size_t g = 0; g < HF_TOML_REF_N_GOOD; ++g) {
        char path[512];
        (void)snprintf(path, sizeof path, "%s%s", FIXTURES, hf_toml_ref_good_files[g]);
        hf_port_status_t st = hf_toml_load(&g_doc, path, g_err, sizeof g_err);
        if (st != HF_PORT_OK) {
            print_error("%s\n", g_err);
        }
        assert_int_equal(st, HF_PORT_OK);
        assert_string_equal(g_err, "");
        uint32_t n_ref = 0;
        for (size_t i = 0; i < HF_TOML_REF_N_ENTRIES; ++i) {
            const hf_toml_ref_entry_t *r = &hf_toml_ref_entries[i];
            if (strcmp(r->file, hf_toml_ref_good_files[g]) != 0) {
                continue;
            }
            ++n_ref;
            const int32_t t = ref_table(&g_doc, r);
            if (t < 0) {
                print_error("%s: table '%s'[%d] not found\n", r->file, r->table, r->aot);
            }
            assert_true(t >= 0);
            const hf_toml_entry_t *e = hf_toml_get(&g_doc, t, r->key);
            if (e == NULL) {
                print_error("%s: [%s] %s not found\n", r->file, r->table, r->key);
            }
            assert_non_null(e);
            assert_int_equal((int)e->type, r->type);
            switch (r->type) {
            case HF_TOML_INT: {
                int64_t v = 0;
                assert_int_equal(hf_toml_get_int(&g_doc, t, r->key, &v), HF_PORT_OK);
                assert_true(v == (int64_t)r->i64);
                break;
            }
            case HF_TOML_FLOAT: {
                double v = 0.0;
                assert_int_equal(hf_toml_get_number(&g_doc, t, r->key, &v), HF_PORT_OK);
                check_num(v, r->kind, r->num);
                break;
            }
            case HF_TOML_BOOL: {
                bool v = false;
                assert_int_equal(hf_toml_get_bool(&g_doc, t, r->key, &v), HF_PORT_OK);
                assert_int_equal(v ? 1 : 0, (int)r->i64);
                break;
            }
            case HF_TOML_STRING: {
                const char *v = NULL;
                assert_int_equal(hf_toml_get_string(&g_doc, t, r->key, &v), HF_PORT_OK);
                assert_int_equal(strlen(v), r->str_len);
                assert_memory_equal(v, r->str, r->str_len);
                break;
            }
            default: {
                const double *v = NULL;
                uint32_t n = 0;
                assert_int_equal(hf_toml_get_array(&g_doc, t, r->key, &v, &n), HF_PORT_OK);
                assert_int_equal(n, r->arr_len);
                for (uint32_t k = 0; k < n; ++k) {
                    check_num(v[k], hf_toml_ref_arr_kind[r->arr_off + k],
                              hf_toml_ref_arr_num[r->arr_off + k]);
                }
                break;
            }
            }
        }
        /* No entry the reference does not have. */
        assert_int_equal(g_doc.n_entries, n_ref);
    }
}

static void test_toml__bad_fixtures_report_file_line_and_reason(void **state)
{
    (void)state;
    for (size_t i = 0; i < HF_TOML_REF_N_BAD; ++i) {
        const hf_toml_ref_bad_t *b = &hf_toml_ref_bad[i];
        char path[512], want[600];
        (void)snprintf(path, sizeof path, "%s%s", FIXTURES, b->file);
        const hf_port_status_t st = hf_toml_load(&g_doc, path, g_err, sizeof g_err);
        (void)snprintf(want, sizeof want, "%s:%u: ", path, b->line);
        if (st != HF_PORT_E_SYNTAX || strncmp(g_err, want, strlen(want)) != 0 ||
            strstr(g_err, b->msg) == NULL) {
            print_error("%s: got st=%d '%s', want line %u and '%s'\n", b->file, (int)st, g_err,
                        b->line, b->msg);
        }
        assert_int_equal(st, HF_PORT_E_SYNTAX);
        assert_memory_equal(g_err, want, strlen(want));
        assert_non_null(strstr(g_err, b->msg));
    }
}

static hf_port_status_t parse_str(const char *text)
{
    return hf_toml_parse(&g_doc, text, strlen(text), "mem.toml", g_err, sizeof g_err);
}

static void test_toml__lookups_report_missing_and_type_errors(void **state)
{
    (void)state;
    assert_int_equal(parse_str("[t]\nn = 1.5\ns = \"x\"\ni = 3\na = [1, 2]\n"), HF_PORT_OK);
    const int32_t t = hf_toml_table(&g_doc, "t");
    assert_true(t > 0);
    double d = -1.0;
    int64_t i = -1;
    const char *s = NULL;
    bool b = false;
    const double *v = NULL;
    uint32_t n = 0;
    assert_int_equal(hf_toml_get_number(&g_doc, t, "missing", &d), HF_PORT_E_MISSING);
    assert_true(d == -1.0); /* untouched on error */
    assert_int_equal(hf_toml_get_number(&g_doc, t, "s", &d), HF_PORT_E_TYPE);
    assert_int_equal(hf_toml_get_int(&g_doc, t, "n", &i), HF_PORT_E_TYPE);
    assert_int_equal(hf_toml_get_number(&g_doc, t, "i", &d), HF_PORT_OK);
    assert_true(d == 3.0);
    assert_int_equal(hf_toml_get_string(&g_doc, t, "n", &s), HF_PORT_E_TYPE);
    assert_int_equal(hf_toml_get_bool(&g_doc, t, "i", &b), HF_PORT_E_TYPE);
    assert_int_equal(hf_toml_get_array(&g_doc, t, "n", &v, &n), HF_PORT_E_TYPE);
    assert_int_equal(hf_toml_get_array(&g_doc, t, "a", &v, &n), HF_PORT_OK);
    assert_int_equal(n, 2);
    assert_int_equal(hf_toml_get_number(&g_doc, 999, "n", &d), HF_PORT_E_ARG);
    assert_int_equal(hf_toml_get_number(&g_doc, -1, "n", &d), HF_PORT_E_ARG);
    assert_int_equal(hf_toml_get_number(NULL, t, "n", &d), HF_PORT_E_ARG);
    assert_int_equal(hf_toml_get_number(&g_doc, t, "n", NULL), HF_PORT_E_ARG);
    assert_int_equal(hf_toml_table(&g_doc, "nope"), -1);
    assert_int_equal(hf_toml_aot_len(&g_doc, "t"), 0);
    assert_int_equal(hf_toml_key_line(&g_doc, t, "a"), 5);
    assert_int_equal(hf_toml_key_line(&g_doc, t, "zz"), 0);
}

static void test_toml__keys_enumerate_in_file_order_for_unknown_key_checks(void **state)
{
    (void)state;
    assert_int_equal(parse_str("[[thr]]\nid = 1\nnmae = \"typo\"\n[[thr]]\nid = 2\n"), HF_PORT_OK);
    assert_int_equal(hf_toml_aot_len(&g_doc, "thr"), 2);
    assert_int_equal(hf_toml_table(&g_doc, "thr"), -1); /* not a plain table */
    const int32_t t0 = hf_toml_aot_at(&g_doc, "thr", 0);
    const int32_t t1 = hf_toml_aot_at(&g_doc, "thr", 1);
    assert_true(t0 > 0 && t1 > t0);
    assert_int_equal(hf_toml_aot_at(&g_doc, "thr", 2), -1);
    assert_int_equal(hf_toml_table_aot_index(&g_doc, t1), 1);
    assert_int_equal(hf_toml_table_line(&g_doc, t1), 4);
    assert_int_equal(hf_toml_key_count(&g_doc, t0), 2);
    uint32_t line = 0;
    assert_string_equal(hf_toml_key_at(&g_doc, t0, 0, &line), "id");
    assert_int_equal(line, 2);
    assert_string_equal(hf_toml_key_at(&g_doc, t0, 1, &line), "nmae");
    assert_int_equal(line, 3);
    assert_null(hf_toml_key_at(&g_doc, t0, 2, &line));
    assert_int_equal(hf_toml_key_count(&g_doc, t1), 1);
    assert_string_equal(hf_toml_table_name(&g_doc, t1), "thr");
    assert_null(hf_toml_table_name(&g_doc, 1000));
}

static void test_toml__capacity_overflow_is_an_error_not_a_crash(void **state)
{
    (void)state;
    /* HF_TOML_MAX_ENTRIES + 1 keys. */
    const size_t cap = (size_t)(HF_TOML_MAX_ENTRIES + 1) * 16U;
    char *text = malloc(cap);
    assert_non_null(text);
    size_t len = 0;
    for (int k = 0; k <= HF_TOML_MAX_ENTRIES; ++k) {
        len += (size_t)snprintf(text + len, cap - len, "k%d = %d\n", k, k);
    }
    assert_int_equal(hf_toml_parse(&g_doc, text, len, "big.toml", g_err, sizeof g_err),
                     HF_PORT_E_CAPACITY);
    char want[64];
    (void)snprintf(want, sizeof want, "big.toml:%d: more than", HF_TOML_MAX_ENTRIES + 1);
    assert_memory_equal(g_err, want, strlen(want));

    /* More array numbers than HF_TOML_MAX_ARRAY_NUMBERS. */
    len = (size_t)snprintf(text, cap, "a = [");
    for (int k = 0; k <= HF_TOML_MAX_ARRAY_NUMBERS && len + 8U < cap; ++k) {
        len += (size_t)snprintf(text + len, cap - len, "1,");
    }
    len += (size_t)snprintf(text + len, cap - len, "]\n");
    assert_int_equal(hf_toml_parse(&g_doc, text, len, "arr.toml", g_err, sizeof g_err),
                     HF_PORT_E_CAPACITY);
    assert_non_null(strstr(g_err, "array numbers"));
    free(text);
}

static void test_toml__io_errors_name_the_file(void **state)
{
    (void)state;
    assert_int_equal(hf_toml_load(&g_doc, FIXTURES "does_not_exist.toml", g_err, sizeof g_err),
                     HF_PORT_E_IO);
    assert_non_null(strstr(g_err, "does_not_exist.toml: cannot open"));
    assert_int_equal(hf_toml_load(&g_doc, FIXTURES, g_err, sizeof g_err), HF_PORT_E_IO);
    assert_int_equal(hf_toml_load(NULL, "x", g_err, sizeof g_err), HF_PORT_E_ARG);
    assert_int_equal(hf_toml_load(&g_doc, NULL, g_err, sizeof g_err), HF_PORT_E_ARG);
    assert_non_null(strstr(g_err, "NULL argument"));
    /* A file one byte over HF_TOML_MAX_FILE_BYTES is a capacity error, not an I/O error. */
    char dir[] = "/tmp/hf_test_toml_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char big[64];
    (void)snprintf(big, sizeof big, "%s/big.toml", dir);
    FILE *f = fopen(big, "wb");
    assert_non_null(f);
    for (long k = 0; k <= HF_TOML_MAX_FILE_BYTES; ++k) {
        assert_int_equal(fputc(k % 64 == 63 ? '\n' : '#', f), k % 64 == 63 ? '\n' : '#');
    }
    assert_int_equal(fclose(f), 0);
    assert_int_equal(hf_toml_load(&g_doc, big, g_err, sizeof g_err), HF_PORT_E_CAPACITY);
    assert_non_null(strstr(g_err, "big.toml: larger than 1048576 bytes"));
    assert_int_equal(remove(big), 0);
    assert_int_equal(rmdir(dir), 0);
    /* A tiny error buffer is truncated, still NUL-terminated. */
    char small[8];
    memset(small, 'x', sizeof small);
    assert_int_equal(hf_toml_parse(&g_doc, "x = ", 4, "a_long_name.toml", small, sizeof small),
                     HF_PORT_E_SYNTAX);
    assert_int_equal(small[7], '\0');
}

static void test_toml__embedded_nul_and_bad_utf8_are_refused(void **state)
{
    (void)state;
    static const char nul[] = "x = 1\ny = \"a\0b\"\n";
    assert_int_equal(hf_toml_parse(&g_doc, nul, sizeof nul - 1U, "nul.toml", g_err, sizeof g_err),
                     HF_PORT_E_SYNTAX);
    assert_non_null(strstr(g_err, "nul.toml:2:"));
    static const char utf[] = "x = 1\n# caf\xc3\n";
    assert_int_equal(hf_toml_parse(&g_doc, utf, sizeof utf - 1U, "u.toml", g_err, sizeof g_err),
                     HF_PORT_E_SYNTAX);
    assert_non_null(strstr(g_err, "u.toml:2:"));
    static const char bom[] = "\xef\xbb\xbfx = 1\n";
    assert_int_equal(hf_toml_parse(&g_doc, bom, sizeof bom - 1U, "b.toml", g_err, sizeof g_err),
                     HF_PORT_E_SYNTAX);
    static const char lone_cr[] = "x = 1\r y = 2\n";
    assert_int_equal(
        hf_toml_parse(&g_doc, lone_cr, sizeof lone_cr - 1U, "cr.toml", g_err, sizeof g_err),
        HF_PORT_E_SYNTAX);
    assert_int_equal(hf_toml_parse(&g_doc, "", 0, "empty.toml", g_err, sizeof g_err), HF_PORT_OK);
    assert_int_equal(hf_toml_table_count(&g_doc), 1);
}

/// xorshift32: deterministic pseudo-random mutations.
static uint32_t rng(uint32_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 17;
    *s ^= *s << 5;
    return *s;
}

static void test_toml__random_mutations_never_crash_and_always_explain(void **state)
{
    (void)state;
    FILE *f = fopen(HF_SOURCE_DIR "/tests/port/toml/good_values.toml", "rb");
    assert_non_null(f);
    static char base[8192];
    static char buf[8192];
    const size_t n = fread(base, 1, sizeof base, f);
    (void)fclose(f);
    assert_true(n > 100U && n < sizeof base);
    static const char alphabet[] = "[]=\"'#.,\n\r\t -+e0x_9aNi\\{}\x01\xff";
    uint32_t seed = 12345U;
    uint32_t n_ok = 0, n_err = 0;
    for (int it = 0; it < 3000; ++it) {
        memcpy(buf, base, n);
        size_t len = n;
        const uint32_t edits = 1U + rng(&seed) % 4U;
        for (uint32_t e = 0; e < edits; ++e) {
            const size_t pos = rng(&seed) % len;
            const uint32_t op = rng(&seed) % 3U;
            const char c = alphabet[rng(&seed) % (sizeof alphabet - 1U)];
            if (op == 0) {
                buf[pos] = c;
            } else if (op == 1 && len + 1U < sizeof buf) {
                memmove(&buf[pos + 1U], &buf[pos], len - pos);
                buf[pos] = c;
                ++len;
            } else if (len > 1U) {
                memmove(&buf[pos], &buf[pos + 1U], len - pos - 1U);
                --len;
            }
        }
        if (rng(&seed) % 8U == 0U) {
            len = rng(&seed) % len; /* truncation */
        }
        const hf_port_status_t st = hf_toml_parse(&g_doc, buf, len, "m.toml", g_err, sizeof g_err);
        if (st == HF_PORT_OK) {
            ++n_ok;
            assert_string_equal(g_err, "");
        } else {
            ++n_err;
            assert_int_equal(st, HF_PORT_E_SYNTAX);
            assert_memory_equal(g_err, "m.toml:", 7);
            assert_true(strlen(g_err) > 10U);
        }
    }
    /* Both outcomes occur, so the test exercises error paths and the happy path. */
    assert_true(n_ok > 50U);
    assert_true(n_err > 500U);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_toml__good_fixtures_match_tomllib),
        cmocka_unit_test(test_toml__bad_fixtures_report_file_line_and_reason),
        cmocka_unit_test(test_toml__lookups_report_missing_and_type_errors),
        cmocka_unit_test(test_toml__keys_enumerate_in_file_order_for_unknown_key_checks),
        cmocka_unit_test(test_toml__capacity_overflow_is_an_error_not_a_crash),
        cmocka_unit_test(test_toml__io_errors_name_the_file),
        cmocka_unit_test(test_toml__embedded_nul_and_bad_utf8_are_refused),
        cmocka_unit_test(test_toml__random_mutations_never_crash_and_always_explain),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
