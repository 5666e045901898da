/// @file hf_toml_dump.c
/// Test helper for tests/cli/test_toml_diff.py: parse each file named on the command line with
/// hf_toml and print one JSON line per file: {"file", "ok", "err", "entries": [[table, aot, key,
/// type, value], ...]}. Numbers are printed as strings ("%.17g", "inf", "-inf", "nan") so that
/// the comparison with tomllib is exact. Exit status 0 unless an argument is missing.
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "hf_toml.h"

static void put_str(const char *s)
{
    (void)putchar('"');
    for (const unsigned char *p = (const unsigned char *)s; *p != '\0'; ++p) {
        if (*p == '"' || *p == '\\') {
            (void)printf("\\%c", *p);
        } else if (*p < 0x20U) {
            (void)printf("\\u%04x", (unsigned)*p);
        } else {
            (void)putchar(*p);
        }
    }
    (void)putchar('"');
}

static void put_num(double v)
{
    if (isnan(v)) {
        (void)fputs("\"nan\"", stdout);
    } else if (isinf(v)) {
        (void)fputs(v > 0.0 ? "\"inf\"" : "\"-inf\"", stdout);
    } else {
        (void)printf("\"%.17g\"", v);
    }
}

int main(int argc, char **argv)
{
    static hf_toml_doc_t doc;
    static char err[512];
    if (argc < 2) {
        (void)fputs("usage: hf_toml_dump FILE...\n", stderr);
        return 2;
    }
    for (int a = 1; a < argc; ++a) {
        const hf_port_status_t st = hf_toml_load(&doc, argv[a], err, sizeof err);
        (void)fputs("{\"file\": ", stdout);
        put_str(argv[a]);
        (void)printf(", \"ok\": %s, \"err\": ", st == HF_PORT_OK ? "true" : "false");
        put_str(err);
        (void)fputs(", \"entries\": [", stdout);
        for (uint32_t e = 0; st == HF_PORT_OK && e < doc.n_entries; ++e) {
            const hf_toml_entry_t *en = &doc.entries[e];
            (void)fputs(e > 0 ? ", [" : "[", stdout);
            put_str(hf_toml_table_name(&doc, en->table));
            (void)printf(", %d, ", (int)hf_toml_table_aot_index(&doc, en->table));
            put_str(&doc.pool[en->key]);
            (void)printf(", \"%s\", ", hf_toml_type_str(en->type));
            switch (en->type) {
            case HF_TOML_INT:
                (void)printf("\"%lld\"", (long long)en->i64);
                break;
            case HF_TOML_FLOAT:
                put_num(en->num);
                break;
            case HF_TOML_BOOL:
                (void)fputs(en->b ? "true" : "false", stdout);
                break;
            case HF_TOML_STRING:
                put_str(&doc.pool[en->str]);
                break;
            case HF_TOML_ARRAY:
                (void)putchar('[');
                for (uint32_t k = 0; k < en->arr_len; ++k) {
                    if (k > 0) {
                        (void)fputs(", ", stdout);
                    }
                    put_num(doc.numbers[en->arr_off + k]);
                }
                (void)putchar(']');
                break;
            }
            (void)putchar(']');
        }
        (void)fputs("]}\n", stdout);
    }
    return fflush(stdout) == 0 ? 0 : 1;
}
