/// @file hf_vessel_load.c
/// Vessel file -> hf_vessel_t with full validation (docs/vessel-file.md).
#include "hf_vessel_load.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hf_geometry.h"

#define DEG2RAD (3.14159265358979323846 / 180.0)

#if defined(__GNUC__)
#define HF_PRINTF_LIKE(f, a) __attribute__((format(printf, f, a)))
#else
#define HF_PRINTF_LIKE(f, a)
#endif

/// Loader context: the document, the error sink, the first error wins.
typedef struct {
    const hf_toml_doc_t *doc;
    char *err;
    size_t err_len;
    hf_port_status_t st;
} ld_t;

/// Longest keyword value (thruster type, allocation method) + NUL; longer is out of range.
enum { LD_WORD_CAP = 16 };

/// Value constraints.
typedef enum {
    C_ANY = 0,    ///< finite
    C_POS = 1,    ///< finite, > 0
    C_NONNEG = 2, ///< finite, >= 0
    C_UNIT = 3    ///< finite, in [0, 1]
} constraint_t;

static hf_port_status_t ld_fail(ld_t *L, hf_port_status_t st, uint32_t line, const char *field,
                                const char *fmt, ...) HF_PRINTF_LIKE(5, 6);

/// Record the first error (status and "file:line: field: message"); later ones are dropped.
static hf_port_status_t ld_fail(ld_t *L, hf_port_status_t st, uint32_t line, const char *field,
                                const char *fmt, ...)
{
    if (L->st != HF_PORT_OK) {
        return L->st;
    }
    L->st = st;
    if (L->err != NULL && L->err_len > 0) {
        int k;
        if (line > 0) {
            k = snprintf(L->err, L->err_len, "%s:%u: %s: ", L->doc->source, (unsigned)line, field);
        } else {
            k = snprintf(L->err, L->err_len, "%s: %s: ", L->doc->source, field);
        }
        if (k >= 0 && (size_t)k < L->err_len) {
            va_list ap;
            va_start(ap, fmt);
            (void)vsnprintf(L->err + k, L->err_len - (size_t)k, fmt, ap);
            va_end(ap);
        }
    }
    return st;
}

static const char *constraint_text(constraint_t c)
{
    switch (c) {
    case C_POS:
        return "must be > 0";
    case C_NONNEG:
        return "must be >= 0";
    case C_UNIT:
        return "must be in [0, 1]";
    case C_ANY:
        break;
    }
    return "must be finite";
}

static bool constraint_ok(constraint_t c, double v)
{
    switch (c) {
    case C_POS:
        return v > 0.0;
    case C_NONNEG:
        return v >= 0.0;
    case C_UNIT:
        return v >= 0.0 && v <= 1.0;
    case C_ANY:
        break;
    }
    return true;
}

/// "table.key" into buf.
static const char *field_name(char *buf, size_t n, const char *tname, const char *key)
{
    (void)snprintf(buf, n, "%s.%s", tname, key);
    return buf;
}

/// A number. Absent: *present = false (required -> error). Returns false on any error.
static bool get_num(ld_t *L, int32_t t, const char *tname, const char *key, bool required,
                    constraint_t c, double *out, bool *present)
{
    char fb[96];
    const hf_toml_entry_t *e = hf_toml_get(L->doc, t, key);
    if (present != NULL) {
        *present = e != NULL;
    }
    if (e == NULL) {
        if (required) {
            (void)ld_fail(L, HF_PORT_E_MISSING, hf_toml_table_line(L->doc, t),
                          field_name(fb, sizeof fb, tname, key), "missing (required)");
            return false;
        }
        return true;
    }
    if (e->type != HF_TOML_INT && e->type != HF_TOML_FLOAT) {
        (void)ld_fail(L, HF_PORT_E_TYPE, e->line, field_name(fb, sizeof fb, tname, key),
                      "must be a number, not a %s", hf_toml_type_str(e->type));
        return false;
    }
    if (!isfinite(e->num)) {
        (void)ld_fail(L, HF_PORT_E_RANGE, e->line, field_name(fb, sizeof fb, tname, key),
                      "must be finite (got %s)", isnan(e->num) ? "nan" : "inf");
        return false;
    }
    if (!constraint_ok(c, e->num)) {
        (void)ld_fail(L, HF_PORT_E_RANGE, e->line, field_name(fb, sizeof fb, tname, key),
                      "%s (got %g)", constraint_text(c), e->num);
        return false;
    }
    *out = e->num;
    return true;
}

/// An array of exactly n numbers, each with constraint c.
static bool get_vec(ld_t *L, int32_t t, const char *tname, const char *key, uint32_t n,
                    constraint_t c, double *out)
{
    char fb[96];
    const hf_toml_entry_t *e = hf_toml_get(L->doc, t, key);
    if (e == NULL) {
        (void)ld_fail(L, HF_PORT_E_MISSING, hf_toml_table_line(L->doc, t),
                      field_name(fb, sizeof fb, tname, key), "missing (required, %u numbers)",
                      (unsigned)n);
        return false;
    }
    if (e->type != HF_TOML_ARRAY) {
        (void)ld_fail(L, HF_PORT_E_TYPE, e->line, field_name(fb, sizeof fb, tname, key),
                      "must be an array of %u numbers, not a %s", (unsigned)n,
                      hf_toml_type_str(e->type));
        return false;
    }
    if (e->arr_len != n) {
        (void)ld_fail(L, HF_PORT_E_TYPE, e->line, field_name(fb, sizeof fb, tname, key),
                      "must have %u elements (got %u)", (unsigned)n, (unsigned)e->arr_len);
        return false;
    }
    for (uint32_t k = 0; k < n; ++k) {
        const double v = L->doc->numbers[e->arr_off + k];
        if (!isfinite(v)) {
            (void)ld_fail(L, HF_PORT_E_RANGE, e->line, field_name(fb, sizeof fb, tname, key),
                          "element %u must be finite (got %s)", (unsigned)k,
                          isnan(v) ? "nan" : "inf");
            return false;
        }
        if (!constraint_ok(c, v)) {
            (void)ld_fail(L, HF_PORT_E_RANGE, e->line, field_name(fb, sizeof fb, tname, key),
                          "element %u %s (got %g)", (unsigned)k, constraint_text(c), v);
            return false;
        }
        out[k] = v;
    }
    return true;
}

static bool get_str(ld_t *L, int32_t t, const char *tname, const char *key, size_t cap,
                    const char **out)
{
    char fb[96];
    const hf_toml_entry_t *e = hf_toml_get(L->doc, t, key);
    if (e == NULL) {
        (void)ld_fail(L, HF_PORT_E_MISSING, hf_toml_table_line(L->doc, t),
                      field_name(fb, sizeof fb, tname, key), "missing (required)");
        return false;
    }
    if (e->type != HF_TOML_STRING) {
        (void)ld_fail(L, HF_PORT_E_TYPE, e->line, field_name(fb, sizeof fb, tname, key),
                      "must be a string, not a %s", hf_toml_type_str(e->type));
        return false;
    }
    const char *s = &L->doc->pool[e->str];
    const size_t len = strlen(s);
    if (len == 0 || len >= cap) {
        (void)ld_fail(L, HF_PORT_E_RANGE, e->line, field_name(fb, sizeof fb, tname, key),
                      "must have 1..%u characters (got %u)", (unsigned)(cap - 1U), (unsigned)len);
        return false;
    }
    *out = s;
    return true;
}

static bool get_int32(ld_t *L, int32_t t, const char *tname, const char *key, int64_t lo,
                      int32_t *out)
{
    char fb[96];
    const hf_toml_entry_t *e = hf_toml_get(L->doc, t, key);
    if (e == NULL) {
        (void)ld_fail(L, HF_PORT_E_MISSING, hf_toml_table_line(L->doc, t),
                      field_name(fb, sizeof fb, tname, key), "missing (required)");
        return false;
    }
    if (e->type != HF_TOML_INT) {
        (void)ld_fail(L, HF_PORT_E_TYPE, e->line, field_name(fb, sizeof fb, tname, key),
                      "must be an integer, not a %s", hf_toml_type_str(e->type));
        return false;
    }
    if (e->i64 < lo || e->i64 > INT32_MAX) {
        (void)ld_fail(L, HF_PORT_E_RANGE, e->line, field_name(fb, sizeof fb, tname, key),
                      "must be in %lld..%ld (got %lld)", (long long)lo, (long)INT32_MAX,
                      (long long)e->i64);
        return false;
    }
    *out = (int32_t)e->i64;
    return true;
}

/// Refuse any key of table t that is not in known[] (NULL-terminated).
static bool check_keys(ld_t *L, int32_t t, const char *tname, const char *const *known)
{
    char fb[96];
    const uint32_t n = hf_toml_key_count(L->doc, t);
    for (uint32_t i = 0; i < n; ++i) {
        uint32_t line = 0;
        const char *k = hf_toml_key_at(L->doc, t, i, &line);
        bool ok = false;
        for (const char *const *q = known; *q != NULL; ++q) {
            if (strcmp(*q, k) == 0) {
                ok = true;
                break;
            }
        }
        if (!ok) {
            (void)ld_fail(L, HF_PORT_E_CONFIG, line, field_name(fb, sizeof fb, tname, k),
                          "unknown key (misspelt? see docs/vessel-file.md)");
            return false;
        }
    }
    return true;
}

static bool is_plant_table(const char *name)
{
    return strcmp(name, "plant") == 0 || strncmp(name, "plant.", 6) == 0;
}

/* Keys of the controller's tables. The plant-only ones (the hull particulars at the end of the
 * [vessel] list) are the plant simulator's to read and check: accepted by name, not read. */
static const char *const k_vessel_keys[] = {
    "name",   "length_m", "allocation",      "control_point_m", "mass_diag", "damp_lin",
    "beam_m", "draft_m",  "displacement_m3", "block_coeff",     NULL};
static const char *const k_control_keys[] = {"kp", "kd", "ki", "ti_s", "bias_feedforward", NULL};
static const char *const k_guidance_keys[] = {"max_speed_m_s", "max_yaw_rate_deg_s",
                                              "max_accel_m_s2", "max_yaw_accel_deg_s2", NULL};
static const char *const k_estimator_keys[] = {"wave_peak_period_s", "wave_damping", "meas_std",
                                               "wave_std", NULL};
static const char *const k_depth_keys[] = {"enabled", "kp_N_m",     "kd_N_s_m",      "ki_N_m_s",
                                           "mass_kg", "damp_N_s_m", "max_speed_m_s", NULL};
static const char *const k_thruster_keys[] = {"id",
                                              "name",
                                              "type",
                                              "position_m",
                                              "direction_deg",
                                              "max_thrust_fwd_N",
                                              "max_thrust_rev_N",
                                              "thrust_coeff_N_s2",
                                              "angle_min_deg",
                                              "angle_max_deg",
                                              "angle_rate_deg_s",
                                              "speed_rate_rpm_s",
                                              "time_const_s",
                                              "power_group",
                                              NULL};

/// A table that must exist.
static int32_t need_table(ld_t *L, const char *name)
{
    const int32_t t = hf_toml_table(L->doc, name);
    if (t < 0 || L->doc->tables[t].implicit) {
        (void)ld_fail(L, HF_PORT_E_MISSING, 0, name, "missing table [%s]", name);
        return -1;
    }
    return t;
}

static hf_real_t R(double v)
{
    return (hf_real_t)v;
}

static bool load_vessel_table(ld_t *L, hf_vessel_t *v)
{
    char fb[96];
    const int32_t t = need_table(L, "vessel");
    if (t < 0 || !check_keys(L, t, "vessel", k_vessel_keys)) {
        return false;
    }
    const char *s = NULL;
    if (!get_str(L, t, "vessel", "name", sizeof v->name, &s)) {
        return false;
    }
    (void)snprintf(v->name, sizeof v->name, "%s", s);
    double d;
    if (!get_num(L, t, "vessel", "length_m", true, C_POS, &d, NULL)) {
        return false;
    }
    v->length_m = R(d);
    if (!get_str(L, t, "vessel", "allocation", LD_WORD_CAP, &s)) {
        return false;
    }
    if (strcmp(s, "walsh") == 0) {
        v->alloc_method = HF_ALLOC_WALSH;
    } else if (strcmp(s, "minpower") == 0) {
        v->alloc_method = HF_ALLOC_MINPOWER;
    } else if (strcmp(s, "auto") == 0) {
        v->alloc_method = HF_ALLOC_AUTO;
    } else {
        return ld_fail(L, HF_PORT_E_CONFIG, hf_toml_key_line(L->doc, t, "allocation"),
                       field_name(fb, sizeof fb, "vessel", "allocation"),
                       "unknown method \"%s\" (walsh, minpower or auto)", s) == HF_PORT_OK;
    }
    double a[3];
    if (!get_vec(L, t, "vessel", "control_point_m", 2, C_ANY, a)) {
        return false;
    }
    v->control_point_m[0] = R(a[0]);
    v->control_point_m[1] = R(a[1]);
    if (!get_vec(L, t, "vessel", "mass_diag", 3, C_POS, a)) {
        return false;
    }
    for (int k = 0; k < 3; ++k) {
        v->mass_diag[k] = R(a[k]);
    }
    if (!get_vec(L, t, "vessel", "damp_lin", 3, C_NONNEG, a)) {
        return false;
    }
    for (int k = 0; k < 3; ++k) {
        v->damp_lin[k] = R(a[k]);
    }
    return true;
}

static bool load_control(ld_t *L, hf_vessel_t *v)
{
    const int32_t t = need_table(L, "control");
    if (t < 0 || !check_keys(L, t, "control", k_control_keys)) {
        return false;
    }
    double kp[3], kd[3], ki[3], ti;
    /* kp > 0: a DP loop without stiffness cannot hold a position ([DP-tanker] eq. 16). */
    if (!get_vec(L, t, "control", "kp", 3, C_POS, kp) ||
        !get_vec(L, t, "control", "kd", 3, C_NONNEG, kd) ||
        !get_vec(L, t, "control", "ki", 3, C_NONNEG, ki) ||
        !get_num(L, t, "control", "ti_s", true, C_POS, &ti, NULL)) {
        return false;
    }
    for (int k = 0; k < 3; ++k) {
        v->gains.kp[k] = R(kp[k]);
        v->gains.kd[k] = R(kd[k]);
        v->gains.ki[k] = R(ki[k]);
    }
    v->gains.ti_s = R(ti);
    const hf_toml_entry_t *e = hf_toml_get(L->doc, t, "bias_feedforward");
    v->bias_feedforward = false;
    if (e != NULL) {
        if (e->type != HF_TOML_BOOL) {
            return ld_fail(L, HF_PORT_E_TYPE, e->line, "control.bias_feedforward",
                           "must be true or false, not a %s",
                           hf_toml_type_str(e->type)) == HF_PORT_OK;
        }
        v->bias_feedforward = e->b;
    }
    return true;
}

static bool load_guidance(ld_t *L, hf_vessel_t *v)
{
    const int32_t t = need_table(L, "guidance");
    if (t < 0 || !check_keys(L, t, "guidance", k_guidance_keys)) {
        return false;
    }
    double sp[2], ac[2], yr, ya;
    if (!get_vec(L, t, "guidance", "max_speed_m_s", 2, C_POS, sp) ||
        !get_num(L, t, "guidance", "max_yaw_rate_deg_s", true, C_POS, &yr, NULL) ||
        !get_vec(L, t, "guidance", "max_accel_m_s2", 2, C_POS, ac) ||
        !get_num(L, t, "guidance", "max_yaw_accel_deg_s2", true, C_POS, &ya, NULL)) {
        return false;
    }
    v->max_speed[0] = R(sp[0]);
    v->max_speed[1] = R(sp[1]);
    v->max_speed[2] = R(yr * DEG2RAD);
    v->max_accel[0] = R(ac[0]);
    v->max_accel[1] = R(ac[1]);
    v->max_accel[2] = R(ya * DEG2RAD);
    return true;
}

static bool load_estimator(ld_t *L, hf_vessel_t *v)
{
    const int32_t t = need_table(L, "estimator");
    if (t < 0 || !check_keys(L, t, "estimator", k_estimator_keys)) {
        return false;
    }
    double tp, z;
    if (!get_num(L, t, "estimator", "wave_peak_period_s", true, C_POS, &tp, NULL) ||
        !get_num(L, t, "estimator", "wave_damping", true, C_UNIT, &z, NULL)) {
        return false;
    }
    v->wave_peak_period_s = R(tp);
    v->wave_damping = R(z);
    /* Optional noise levels [m, m, deg]; absent = 0 = the EKF's defaults (docs/ekf.md). */
    static const char *const std_keys[2] = {"meas_std", "wave_std"};
    for (int q = 0; q < 2; ++q) {
        hf_real_t *dst = q == 0 ? v->meas_std : v->wave_std;
        double a[3] = {0.0, 0.0, 0.0};
        if (hf_toml_get(L->doc, t, std_keys[q]) != NULL &&
            !get_vec(L, t, "estimator", std_keys[q], 3, C_POS, a)) {
            return false;
        }
        dst[0] = R(a[0]);
        dst[1] = R(a[1]);
        dst[2] = R(a[2] * DEG2RAD);
    }
    return true;
}

static bool load_depth(ld_t *L, hf_vessel_t *v)
{
    char fb[96];
    memset(&v->depth, 0, sizeof v->depth);
    const int32_t t = hf_toml_table(L->doc, "depth");
    if (t < 0) {
        return true; /* optional: no heave loop */
    }
    if (!check_keys(L, t, "depth", k_depth_keys)) {
        return false;
    }
    const hf_toml_entry_t *e = hf_toml_get(L->doc, t, "enabled");
    if (e == NULL) {
        return ld_fail(L, HF_PORT_E_MISSING, hf_toml_table_line(L->doc, t), "depth.enabled",
                       "missing (required when [depth] is present)") == HF_PORT_OK;
    }
    if (e->type != HF_TOML_BOOL) {
        return ld_fail(L, HF_PORT_E_TYPE, e->line, "depth.enabled",
                       "must be true or false, not a %s", hf_toml_type_str(e->type)) == HF_PORT_OK;
    }
    const bool en = e->b;
    double kp = 0.0, kd = 0.0, ki = 0.0, m = 0.0, dmp = 0.0, vmax = 0.0;
    /* With enabled = false the gains may be left out; present values are still checked. */
    if (!get_num(L, t, "depth", "kp_N_m", en, C_POS, &kp, NULL) ||
        !get_num(L, t, "depth", "kd_N_s_m", en, C_NONNEG, &kd, NULL) ||
        !get_num(L, t, "depth", "ki_N_m_s", en, C_NONNEG, &ki, NULL) ||
        !get_num(L, t, "depth", "mass_kg", en, C_POS, &m, NULL) ||
        !get_num(L, t, "depth", "damp_N_s_m", en, C_NONNEG, &dmp, NULL) ||
        !get_num(L, t, "depth", "max_speed_m_s", en, C_POS, &vmax, NULL)) {
        return false;
    }
    if (en) {
        bool any_vertical = false;
        for (uint32_t i = 0; i < v->n_thrusters; ++i) {
            any_vertical = any_vertical || v->thr[i].type == HF_THR_VERTICAL;
        }
        if (!any_vertical) {
            return ld_fail(L, HF_PORT_E_CONFIG, e->line,
                           field_name(fb, sizeof fb, "depth", "enabled"),
                           "true needs at least one thruster of type \"vertical\"") == HF_PORT_OK;
        }
    }
    v->depth.enabled = en;
    v->depth.kp_N_m = R(kp);
    v->depth.kd_N_s_m = R(kd);
    v->depth.ki_N_m_s = R(ki);
    v->depth.mass_kg = R(m);
    v->depth.damp_N_s_m = R(dmp);
    v->depth.max_speed_m_s = R(vmax);
    return true;
}

static bool parse_type(const char *s, hf_thruster_type_t *out)
{
    for (int k = 0; k < (int)HF_THR_TYPE_COUNT; ++k) {
        if (strcmp(s, hf_thruster_type_str((hf_thruster_type_t)k)) == 0) {
            *out = (hf_thruster_type_t)k;
            return true;
        }
    }
    return false;
}

static bool load_thruster(ld_t *L, int32_t t, uint32_t idx, hf_thruster_cfg_t *th)
{
    char tn[32];
    char fb[96];
    (void)snprintf(tn, sizeof tn, "thruster[%u]", (unsigned)idx);
    memset(th, 0, sizeof *th);
    if (!check_keys(L, t, tn, k_thruster_keys)) {
        return false;
    }
    const char *s = NULL;
    if (!get_int32(L, t, tn, "id", 0, &th->id) || !get_str(L, t, tn, "name", sizeof th->name, &s)) {
        return false;
    }
    (void)snprintf(th->name, sizeof th->name, "%s", s);
    if (!get_str(L, t, tn, "type", LD_WORD_CAP, &s)) {
        return false;
    }
    if (!parse_type(s, &th->type)) {
        return ld_fail(L, HF_PORT_E_CONFIG, hf_toml_key_line(L->doc, t, "type"),
                       field_name(fb, sizeof fb, tn, "type"),
                       "unknown thruster type \"%s\" (tunnel, fixed, azimuth, main_rudder or "
                       "vertical)",
                       s) == HF_PORT_OK;
    }
    double pos[3];
    if (!get_vec(L, t, tn, "position_m", 3, C_ANY, pos)) {
        return false;
    }
    th->x_m = R(pos[0]);
    th->y_m = R(pos[1]);
    th->z_m = R(pos[2]);

    const bool axial = th->type == HF_THR_TUNNEL || th->type == HF_THR_FIXED;
    const bool rotating = th->type == HF_THR_AZIMUTH || th->type == HF_THR_MAIN_RUDDER;
    double dir = 0.0;
    bool has = false;
    if (th->type == HF_THR_VERTICAL) {
        if (hf_toml_get(L->doc, t, "direction_deg") != NULL) {
            return ld_fail(L, HF_PORT_E_CONFIG, hf_toml_key_line(L->doc, t, "direction_deg"),
                           field_name(fb, sizeof fb, tn, "direction_deg"),
                           "does not apply to a vertical thruster (+thrust is along +z)") ==
                   HF_PORT_OK;
        }
    } else if (!get_num(L, t, tn, "direction_deg", axial, C_ANY, &dir, &has)) {
        return false;
    }
    th->direction_rad = R(dir * DEG2RAD);

    double fwd, rev, k, srate, tc;
    if (!get_num(L, t, tn, "max_thrust_fwd_N", true, C_POS, &fwd, NULL) ||
        !get_num(L, t, tn, "max_thrust_rev_N", true, C_NONNEG, &rev, NULL) ||
        !get_num(L, t, tn, "thrust_coeff_N_s2", true, C_POS, &k, NULL) ||
        !get_num(L, t, tn, "speed_rate_rpm_s", true, C_POS, &srate, NULL) ||
        !get_num(L, t, tn, "time_const_s", true, C_NONNEG, &tc, NULL) ||
        !get_int32(L, t, tn, "power_group", 0, &th->power_group)) {
        return false;
    }
    th->max_fwd_N = R(fwd);
    th->max_rev_N = R(rev);
    th->k_thrust_N_s2 = R(k);
    th->speed_rate_rps_s = R(srate / 60.0);
    th->time_const_s = R(tc);

    static const char *const angle_keys[] = {"angle_min_deg", "angle_max_deg", "angle_rate_deg_s"};
    if (rotating) {
        double amin, amax, arate;
        if (!get_num(L, t, tn, "angle_min_deg", true, C_ANY, &amin, NULL) ||
            !get_num(L, t, tn, "angle_max_deg", true, C_ANY, &amax, NULL) ||
            !get_num(L, t, tn, "angle_rate_deg_s", true, C_POS, &arate, NULL)) {
            return false;
        }
        const uint32_t line = hf_toml_key_line(L->doc, t, "angle_max_deg");
        if (amin > amax) {
            return ld_fail(L, HF_PORT_E_RANGE, line, field_name(fb, sizeof fb, tn, "angle_max_deg"),
                           "angle_min_deg (%g) > angle_max_deg (%g)", amin, amax) == HF_PORT_OK;
        }
        if (amin < -360.0 || amax > 360.0 || amax - amin > 360.0) {
            return ld_fail(L, HF_PORT_E_RANGE, line, field_name(fb, sizeof fb, tn, "angle_max_deg"),
                           "sector [%g, %g] deg must lie in [-360, 360] and span <= 360 deg", amin,
                           amax) == HF_PORT_OK;
        }
        if (th->type == HF_THR_MAIN_RUDDER &&
            !(amin > -90.0 && amax < 90.0 && amin <= 0.0 && amax >= 0.0)) {
            return ld_fail(L, HF_PORT_E_RANGE, line, field_name(fb, sizeof fb, tn, "angle_max_deg"),
                           "rudder limits [%g, %g] deg must contain 0 and lie within (-90, 90)",
                           amin, amax) == HF_PORT_OK;
        }
        th->angle_min_rad = R(amin * DEG2RAD);
        th->angle_max_rad = R(amax * DEG2RAD);
        th->angle_rate_rad_s = R(arate * DEG2RAD);
    } else {
        for (size_t q = 0; q < sizeof angle_keys / sizeof angle_keys[0]; ++q) {
            if (hf_toml_get(L->doc, t, angle_keys[q]) != NULL) {
                return ld_fail(L, HF_PORT_E_CONFIG, hf_toml_key_line(L->doc, t, angle_keys[q]),
                               field_name(fb, sizeof fb, tn, angle_keys[q]),
                               "does not apply to a thruster of type \"%s\"",
                               hf_thruster_type_str(th->type)) == HF_PORT_OK;
            }
        }
    }
    return true;
}

static bool load_thrusters(ld_t *L, hf_vessel_t *v)
{
    char fb[96];
    const uint32_t n = hf_toml_aot_len(L->doc, "thruster");
    if (n == 0) {
        return ld_fail(L, HF_PORT_E_MISSING, 0, "thruster", "no [[thruster]] entries") ==
               HF_PORT_OK;
    }
    if (n > HF_MAX_THRUSTERS) {
        const int32_t t = hf_toml_aot_at(L->doc, "thruster", HF_MAX_THRUSTERS);
        (void)snprintf(fb, sizeof fb, "thruster[%u]", (unsigned)HF_MAX_THRUSTERS);
        return ld_fail(L, HF_PORT_E_CAPACITY, hf_toml_table_line(L->doc, t), fb,
                       "too many thrusters: %u, at most HF_MAX_THRUSTERS = %u", (unsigned)n,
                       (unsigned)HF_MAX_THRUSTERS) == HF_PORT_OK;
    }
    v->n_thrusters = 0;
    for (uint32_t i = 0; i < n; ++i) {
        const int32_t t = hf_toml_aot_at(L->doc, "thruster", i);
        if (!load_thruster(L, t, i, &v->thr[i])) {
            return false;
        }
        for (uint32_t j = 0; j < i; ++j) {
            if (v->thr[j].id == v->thr[i].id) {
                (void)snprintf(fb, sizeof fb, "thruster[%u].id", (unsigned)i);
                return ld_fail(L, HF_PORT_E_CONFIG, hf_toml_key_line(L->doc, t, "id"), fb,
                               "duplicate id %d (also thruster[%u], line %u)", (int)v->thr[i].id,
                               (unsigned)j,
                               (unsigned)hf_toml_key_line(L->doc,
                                                          hf_toml_aot_at(L->doc, "thruster", j),
                                                          "id")) == HF_PORT_OK;
            }
        }
        v->n_thrusters = i + 1U;
    }
    return true;
}

/// Tables other than the known ones (and plant.*) are refused; so are keys at the top level.
static bool check_tables(ld_t *L)
{
    static const char *const known[] = {"vessel",    "control", "guidance",
                                        "estimator", "depth",   "thruster"};
    const uint32_t nt = hf_toml_table_count(L->doc);
    for (uint32_t t = 0; t < nt; ++t) {
        const char *name = hf_toml_table_name(L->doc, (int32_t)t);
        if (t == 0) {
            uint32_t line = 0;
            const char *k = hf_toml_key_at(L->doc, 0, 0, &line);
            if (k != NULL) {
                return ld_fail(L, HF_PORT_E_CONFIG, line, k,
                               "unknown top-level key (keys belong in a [table])") == HF_PORT_OK;
            }
            continue;
        }
        if (is_plant_table(name)) {
            continue;
        }
        bool ok = false;
        for (size_t q = 0; q < sizeof known / sizeof known[0]; ++q) {
            ok = ok || strcmp(name, known[q]) == 0;
        }
        const bool is_aot = hf_toml_table_aot_index(L->doc, (int32_t)t) >= 0;
        if (ok && is_aot != (strcmp(name, "thruster") == 0)) {
            return ld_fail(L, HF_PORT_E_CONFIG, hf_toml_table_line(L->doc, (int32_t)t), name,
                           is_aot ? "must be a [table], not an [[array of tables]]"
                                  : "must be an [[array of tables]] ([[thruster]])") == HF_PORT_OK;
        }
        if (!ok) {
            return ld_fail(L, HF_PORT_E_CONFIG, hf_toml_table_line(L->doc, (int32_t)t), name,
                           "unknown table (misspelt? see docs/vessel-file.md)") == HF_PORT_OK;
        }
    }
    return true;
}

hf_port_status_t hf_vessel_from_toml(const hf_toml_doc_t *doc, hf_vessel_t *out, char *err,
                                     size_t err_len)
{
    if (err != NULL && err_len > 0) {
        err[0] = '\0';
    }
    if (doc == NULL || out == NULL) {
        if (err != NULL && err_len > 0) {
            (void)snprintf(err, err_len, "hf_vessel_from_toml: NULL argument");
        }
        return HF_PORT_E_ARG;
    }
    ld_t L;
    L.doc = doc;
    L.err = err;
    L.err_len = err_len;
    L.st = HF_PORT_OK;
    memset(out, 0, sizeof *out);

    if (!check_tables(&L) || !load_vessel_table(&L, out) || !load_control(&L, out) ||
        !load_guidance(&L, out) || !load_estimator(&L, out) || !load_thrusters(&L, out) ||
        !load_depth(&L, out)) {
        return L.st;
    }

    /* The layout must act in surge, sway and yaw with every thruster working. */
    hf_cfgmat_t cm_storage; /* about 1 KB; port code runs on a Linux stack */
    hf_cfgmat_t *cm = &cm_storage;
    const hf_status_t st = hf_cfgmat_build(cm, out);
    if (st != HF_OK) {
        return ld_fail(&L, hf_port_status_from_core(st), 0, "thruster",
                       "cannot build the configuration matrix: %s", hf_status_str(st));
    }
    const uint64_t all = cm->m >= 64 ? ~(uint64_t)0 : (((uint64_t)1 << cm->m) - 1U);
    const uint32_t rank = hf_cfgmat_rank(cm, all);
    if (rank < HF_DOF) {
        return ld_fail(&L, HF_PORT_E_UNDERACTUATED, 0, "thruster",
                       "the horizontal thrusters cannot control surge, sway and yaw (rank of T "
                       "over all %u columns is %u < 3)",
                       (unsigned)cm->m, (unsigned)rank);
    }
    return HF_PORT_OK;
}

hf_port_status_t hf_vessel_load(const char *path, hf_vessel_t *out, char *err, size_t err_len)
{
    if (err != NULL && err_len > 0) {
        err[0] = '\0';
    }
    if (path == NULL || out == NULL) {
        if (err != NULL && err_len > 0) {
            (void)snprintf(err, err_len, "hf_vessel_load: NULL argument");
        }
        return HF_PORT_E_ARG;
    }
    hf_toml_doc_t *doc = malloc(sizeof *doc);
    if (doc == NULL) {
        if (err != NULL && err_len > 0) {
            (void)snprintf(err, err_len, "%s: out of memory", path);
        }
        return HF_PORT_E_NOMEM;
    }
    /* The parser's status (I/O, syntax, capacity, memory) is already a port status. */
    hf_port_status_t st = hf_toml_load(doc, path, err, err_len);
    if (st == HF_PORT_OK) {
        st = hf_vessel_from_toml(doc, out, err, err_len);
    }
    free(doc);
    return st;
}

const char *hf_alloc_method_str(hf_alloc_method_t m)
{
    switch (m) {
    case HF_ALLOC_AUTO:
        return "auto";
    case HF_ALLOC_WALSH:
        return "walsh";
    case HF_ALLOC_MINPOWER:
        return "minpower";
    }
    return "?";
}
