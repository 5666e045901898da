/// @file hf_core_util.c
/// Argument parsing and vessel loading shared by the hf-core commands.
#include "hf_core_cmds.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hf_geometry.h"
#include "hf_vessel_load.h"

int hf_core_usage_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    (void)fprintf(stderr, "hf-core %s: ", cmd);
    va_start(ap, fmt);
    (void)vfprintf(stderr, fmt, ap);
    va_end(ap);
    (void)fprintf(stderr, "\n(try 'hf-core %s --help')\n", cmd);
    return HF_CORE_EXIT_USAGE;
}

int hf_core_opt_value(const char *cmd, int argc, char **argv, int *i, const char *name,
                      const char **val)
{
    const char *a = argv[*i];
    const size_t n = strlen(name);
    if (strncmp(a, name, n) != 0) {
        return 0;
    }
    if (a[n] == '=') {
        *val = a + n + 1;
        return 1;
    }
    if (a[n] != '\0') {
        return 0;
    }
    if (*i + 1 >= argc) {
        (void)hf_core_usage_error(cmd, "option %s needs a value", name);
        return -1;
    }
    *i += 1;
    *val = argv[*i];
    return 1;
}

int hf_core_opt_once(const char *cmd, int argc, char **argv, int *i, const char *name,
                     const char **slot)
{
    const char *val = NULL;
    const int r = hf_core_opt_value(cmd, argc, argv, i, name, &val);
    if (r <= 0) {
        return r;
    }
    if (*slot != NULL) {
        (void)hf_core_usage_error(cmd, "%s given twice", name);
        return -1;
    }
    *slot = val;
    return 1;
}

bool hf_core_parse_reals(const char *s, double *out, uint32_t n_max, uint32_t *n)
{
    uint32_t k = 0;
    const char *p = s;
    if (s == NULL || *s == '\0') {
        return false;
    }
    for (;;) {
        char *end = NULL;
        errno = 0;
        const double v = strtod(p, &end);
        /* ERANGE on underflow (subnormal or zero result) is fine; on overflow v is inf. */
        if (end == p || !isfinite(v) || k >= n_max) {
            return false;
        }
        out[k++] = v;
        if (*end == '\0') {
            break;
        }
        if (*end != ',') {
            return false;
        }
        p = end + 1;
    }
    *n = k;
    return true;
}

bool hf_core_parse_ints(const char *s, int32_t *out, uint32_t n_max, uint32_t *n)
{
    uint32_t k = 0;
    const char *p = s;
    if (s == NULL || *s == '\0') {
        return false;
    }
    for (;;) {
        char *end = NULL;
        errno = 0;
        const long long v = strtoll(p, &end, 10);
        if (end == p || errno == ERANGE || v < INT32_MIN || v > INT32_MAX || k >= n_max) {
            return false;
        }
        out[k++] = (int32_t)v;
        if (*end == '\0') {
            break;
        }
        if (*end != ',') {
            return false;
        }
        p = end + 1;
    }
    *n = k;
    return true;
}

int hf_core_load_vessel(const char *cmd, const char *path, hf_vessel_t *out)
{
    char err[512];
    const hf_port_status_t st = hf_vessel_load(path, out, err, sizeof err);
    if (st != HF_PORT_OK) {
        (void)fprintf(stderr, "hf-core %s: %s\n", cmd, err);
        return HF_CORE_EXIT_BAD_FILE;
    }
    return HF_CORE_EXIT_OK;
}

void hf_core_col_label(const hf_vessel_t *v, uint32_t thr_index, uint32_t kind, char *buf,
                       uint32_t len)
{
    const char *k = kind == HF_COL_FX ? "fx" : kind == HF_COL_FY ? "fy" : "axial";
    (void)snprintf(buf, len, "%s:%s", v->thr[thr_index].name, k);
}
