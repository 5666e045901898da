/// @file test_vessel_load.c
/// hf_vessel_load: the shipped vessel files load with the expected SI values, and every class
/// of bad file is refused with file:line, the field name and the problem. Bad files are made by
/// one textual edit of a small valid vessel (kBase) and written to a temporary directory.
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

#include "hf_geometry.h"
#include "hf_vessel_load.h"

#define VESSELS HF_SOURCE_DIR "/config/vessels/"
#define PI      3.14159265358979323846

#if HF_REAL_IS_FLOAT
#define REL_TOL 1e-6
#else
#define REL_TOL 1e-12
#endif

static char g_dir[256];
static char g_err[512];
static hf_vessel_t g_v;

/// A valid two-thruster vessel; line numbers are quoted by the cases below.
static const char kBase[] = "[vessel]\n"                             /* 1 */
                            "name = \"mini\"\n"                      /* 2 */
                            "length_m = 10.0\n"                      /* 3 */
                            "allocation = \"minpower\"\n"            /* 4 */
                            "control_point_m = [0.0, 0.0]\n"         /* 5 */
                            "mass_diag = [1000.0, 1500.0, 8000.0]\n" /* 6 */
                            "damp_lin = [100.0, 200.0, 500.0]\n"     /* 7 */
                            "[control]\n"                            /* 8 */
                            "kp = [1.0, 1.0, 1.0]\n"                 /* 9 */
                            "kd = [2.0, 2.0, 2.0]\n"                 /* 10 */
                            "ki = [0.1, 0.1, 0.1]\n"                 /* 11 */
                            "ti_s = 10.0\n"                          /* 12 */
                            "[guidance]\n"                           /* 13 */
                            "max_speed_m_s = [1.0, 0.5]\n"           /* 14 */
                            "max_yaw_rate_deg_s = 5.0\n"             /* 15 */
                            "max_accel_m_s2 = [0.1, 0.05]\n"         /* 16 */
                            "max_yaw_accel_deg_s2 = 1.0\n"           /* 17 */
                            "[estimator]\n"                          /* 18 */
                            "wave_peak_period_s = 8.0\n"             /* 19 */
                            "wave_damping = 0.1\n"                   /* 20 */
                            "[[thruster]]\n"                         /* 21 */
                            "id = 1\n"                               /* 22 */
                            "name = \"bow tunnel\"\n"                /* 23 */
                            "type = \"tunnel\"\n"                    /* 24 */
                            "position_m = [4.0, 0.0, 1.0]\n"         /* 25 */
                            "direction_deg = 90.0\n"                 /* 26 */
                            "max_thrust_fwd_N = 1000.0\n"            /* 27 */
                            "max_thrust_rev_N = 800.0\n"             /* 28 */
                            "thrust_coeff_N_s2 = 2.0\n"              /* 29 */
                            "speed_rate_rpm_s = 10.0\n"              /* 30 */
                            "time_const_s = 1.0\n"                   /* 31 */
                            "power_group = 1\n"                      /* 32 */
                            "[[thruster]]\n"                         /* 33 */
                            "id = 2\n"                               /* 34 */
                            "name = \"stern azimuth\"\n"             /* 35 */
                            "type = \"azimuth\"\n"                   /* 36 */
                            "position_m = [-4.0, 0.0, 1.0]\n"        /* 37 */
                            "max_thrust_fwd_N = 2000.0\n"            /* 38 */
                            "max_thrust_rev_N = 0.0\n"               /* 39 */
                            "thrust_coeff_N_s2 = 3.0\n"              /* 40 */
                            "angle_min_deg = -180.0\n"               /* 41 */
                            "angle_max_deg = 180.0\n"                /* 42 */
                            "angle_rate_deg_s = 10.0\n"              /* 43 */
                            "speed_rate_rpm_s = 10.0\n"              /* 44 */
                            "time_const_s = 2.0\n"                   /* 45 */
                            "power_group = 2\n";                     /* 46 */

static int setup(void **state)
{
    (void)state;
    (void)snprintf(g_dir, sizeof g_dir, "/tmp/hf_test_vessel_XXXXXX");
    return mkdtemp(g_dir) != NULL ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[300];
    (void)snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_dir);
    return system(cmd) == 0 ? 0 : -1;
}

/// Write text to <tmpdir>/<name>.toml; path out.
static void write_file(const char *name, const char *text, char *path, size_t n)
{
    (void)snprintf(path, n, "%s/%s.toml", g_dir, name);
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(text, 1, strlen(text), f), strlen(text));
    assert_int_equal(fclose(f), 0);
}

/// kBase with `old` (must occur exactly once) replaced by `new_text`, into a static buffer.
static const char *edit(const char *base, const char *old, const char *new_text)
{
    static char buf[2][8192];
    static int which = 0;
    char *out = buf[which];
    which ^= 1;
    const char *p = strstr(base, old);
    assert_non_null(p);
    assert_null(strstr(p + 1, old));
    const size_t pre = (size_t)(p - base);
    assert_true(strlen(base) + strlen(new_text) < sizeof buf[0]);
    memcpy(out, base, pre);
    (void)snprintf(out + pre, sizeof buf[0] - pre, "%s%s", new_text, p + strlen(old));
    return out;
}

static void assert_near_rel(double got, double want)
{
    const double tol = REL_TOL * fmax(fabs(want), 1e-300);
    if (!(fabs(got - want) <= tol)) {
        print_error("got %.17g want %.17g\n", got, want);
    }
    assert_true(fabs(got - want) <= tol);
}

/* ---- the shipped files ------------------------------------------------------------------ */

static void test_vessel_load__base_fixture_is_valid(void **state)
{
    (void)state;
    char path[512];
    write_file("base", kBase, path, sizeof path);
    hf_port_status_t st = hf_vessel_load(path, &g_v, g_err, sizeof g_err);
    if (st != HF_PORT_OK) {
        print_error("%s\n", g_err);
    }
    assert_int_equal(st, HF_PORT_OK);
    assert_string_equal(g_err, "");
    assert_int_equal(g_v.n_thrusters, 2);
    /* azimuth without direction_deg: zero-command angle 0 */
    assert_true((double)g_v.thr[1].direction_rad == 0.0);
    assert_false(g_v.depth.enabled);
}

static void test_vessel_load__shuttle_tanker_has_the_dp_tanker_values_in_si(void **state)
{
    (void)state;
    hf_port_status_t st = hf_vessel_load(VESSELS "shuttle_tanker.toml", &g_v, g_err, sizeof g_err);
    if (st != HF_PORT_OK) {
        print_error("%s\n", g_err);
    }
    assert_int_equal(st, HF_PORT_OK);
    assert_string_equal(g_v.name, "shuttle_tanker");
    assert_int_equal(g_v.alloc_method, HF_ALLOC_MINPOWER);
    assert_near_rel((double)g_v.length_m, 278.0);
    assert_near_rel((double)g_v.control_point_m[0], 120.0);
    assert_near_rel((double)g_v.mass_diag[2], 1.45e12);
    assert_near_rel((double)g_v.damp_lin[1], 1.34e6);
    /* [DP-tanker] Table 2 in SI, except the yaw gains (kp 2x, kd 6x Table 2: docs/vessel-file.md)
     */
    assert_near_rel((double)g_v.gains.kp[1], 7.6e4);
    assert_near_rel((double)g_v.gains.kp[2], 7.0e8);
    assert_near_rel((double)g_v.gains.kd[2], 1.86e10);
    assert_near_rel((double)g_v.gains.kd[0], 4.4e6);
    assert_near_rel((double)g_v.gains.ki[1], 7.6e2);
    assert_near_rel((double)g_v.gains.ti_s, 100.0);
    /* guidance: deg -> rad */
    assert_near_rel((double)g_v.max_speed[1], 0.3);
    assert_near_rel((double)g_v.max_speed[2], 0.3 * PI / 180.0);
    assert_near_rel((double)g_v.max_accel[2], 0.01 * PI / 180.0);
    assert_near_rel((double)g_v.wave_peak_period_s, 8.64);
    assert_false(g_v.depth.enabled);

    assert_int_equal(g_v.n_thrusters, 6);
    static const int32_t ids[6] = {1, 2, 3, 4, 5, 6};
    static const hf_thruster_type_t types[6] = {HF_THR_TUNNEL,  HF_THR_TUNNEL, HF_THR_AZIMUTH,
                                                HF_THR_AZIMUTH, HF_THR_TUNNEL, HF_THR_MAIN_RUDDER};
    static const double x_m[6] = {122.0, 116.0, 108.0, -118.0, -126.0, -135.0};
    static const double fwd[6] = {300e3, 300e3, 350e3, 350e3, 250e3, 1500e3};
    static const double rev[6] = {300e3, 300e3, 0.0, 210e3, 250e3, 900e3};
    static const double k[6] = {2.45e4, 2.45e4, 3.9e4, 3.9e4, 2.0e4, 6.7e5};
    static const double rpm_s[6] = {20.0, 20.0, 15.0, 15.0, 20.0, 6.0};
    static const double tc[6] = {2.0, 2.0, 3.0, 3.0, 2.0, 6.0};
    static const int32_t grp[6] = {1, 2, 1, 3, 4, 5};
    for (int i = 0; i < 6; ++i) {
        const hf_thruster_cfg_t *t = &g_v.thr[i];
        assert_int_equal(t->id, ids[i]);
        assert_int_equal(t->type, types[i]);
        assert_near_rel((double)t->x_m, x_m[i]);
        assert_true((double)t->y_m == 0.0);
        assert_near_rel((double)t->max_fwd_N, fwd[i]);
        assert_true((double)t->max_rev_N == rev[i]);
        assert_near_rel((double)t->k_thrust_N_s2, k[i]);
        assert_near_rel((double)t->speed_rate_rps_s, rpm_s[i] / 60.0);
        assert_near_rel((double)t->time_const_s, tc[i]);
        assert_int_equal(t->power_group, grp[i]);
    }
    assert_string_equal(g_v.thr[2].name, "No.3 bow azimuth");
    assert_near_rel((double)g_v.thr[0].direction_rad, PI / 2.0);
    assert_near_rel((double)g_v.thr[2].angle_rate_rad_s, 9.0 * PI / 180.0);
    assert_near_rel((double)g_v.thr[2].angle_min_rad, -PI);
    assert_near_rel((double)g_v.thr[5].angle_max_rad, 35.0 * PI / 180.0);
    assert_near_rel((double)g_v.thr[5].angle_rate_rad_s, 2.3 * PI / 180.0);
    /* the paper's worst single failure: power group 1 = No.1 + No.3. */
    assert_int_equal(hf_vessel_group_mask(&g_v, 1), (1U << 0) | (1U << 2));
}

static void test_vessel_load__rov_has_a_walsh_x_layout_and_depth_loop(void **state)
{
    (void)state;
    hf_port_status_t st = hf_vessel_load(VESSELS "rov_ukwial.toml", &g_v, g_err, sizeof g_err);
    if (st != HF_PORT_OK) {
        print_error("%s\n", g_err);
    }
    assert_int_equal(st, HF_PORT_OK);
    assert_int_equal(g_v.alloc_method, HF_ALLOC_WALSH);
    assert_int_equal(g_v.n_thrusters, 6);
    assert_int_equal(g_v.thr[4].type, HF_THR_VERTICAL);
    assert_int_equal(g_v.thr[5].type, HF_THR_VERTICAL);
    assert_true(g_v.depth.enabled);
    assert_near_rel((double)g_v.depth.kp_N_m, 400.0);
    assert_near_rel((double)g_v.depth.max_speed_m_s, 0.3);
    assert_near_rel((double)g_v.max_speed[2], 30.0 * PI / 180.0);
    assert_near_rel((double)g_v.thr[0].speed_rate_rps_s, 50.0);
    for (int32_t g = 1; g <= 6; ++g) {
        assert_int_equal(hf_vessel_group_mask(&g_v, g), 1U << (g - 1));
    }
    /* T = Q W' with W' = sequency rows 1, 2, 3 of W4 (walsh-allocation.md). */
    static hf_cfgmat_t cm;
    assert_int_equal(hf_cfgmat_build(&cm, &g_v), HF_PORT_OK);
    assert_int_equal(cm.m, 4);
    static const int w[3][4] = {{1, 1, -1, -1}, {1, -1, -1, 1}, {1, -1, 1, -1}};
    const double c = cos(PI / 4.0);
    const double q[3] = {c, c, 0.5 * c - 0.25 * c};
    for (int r = 0; r < 3; ++r) {
        for (int j = 0; j < 4; ++j) {
            assert_true(fabs((double)cm.t[r][j] - q[r] * w[r][j]) < 1e-6);
        }
    }
}

/* ---- one test per class of bad file ----------------------------------------------------- */

/// Load text, expect status st and a message "<path>:<line>: <msg...>" (line 0: no line).
static void expect_refusal(const char *name, const char *text, hf_port_status_t st, unsigned line,
                           const char *msg)
{
    char path[512], want[600];
    write_file(name, text, path, sizeof path);
    memset(&g_v, 0x5a, sizeof g_v);
    const hf_port_status_t got = hf_vessel_load(path, &g_v, g_err, sizeof g_err);
    if (line > 0) {
        (void)snprintf(want, sizeof want, "%s:%u: ", path, line);
    } else {
        (void)snprintf(want, sizeof want, "%s: ", path);
    }
    if (got != st || strncmp(g_err, want, strlen(want)) != 0 || strstr(g_err, msg) == NULL) {
        print_error("%s: got %d '%s'\n   want %d '%s...%s'\n", name, (int)got, g_err, (int)st, want,
                    msg);
    }
    assert_int_equal(got, st);
    assert_memory_equal(g_err, want, strlen(want));
    assert_non_null(strstr(g_err, msg));
}

static void test_vessel_load__missing_field_is_named(void **state)
{
    (void)state;
    expect_refusal("missing", edit(kBase, "max_thrust_fwd_N = 2000.0\n", ""), HF_PORT_E_MISSING, 33,
                   "thruster[1].max_thrust_fwd_N: missing");
    expect_refusal("missing_table",
                   edit(kBase, "[estimator]\nwave_peak_period_s = 8.0\nwave_damping = 0.1\n", ""),
                   HF_PORT_E_MISSING, 0, "missing table [estimator]");
    expect_refusal("missing_dir", edit(kBase, "direction_deg = 90.0\n", ""), HF_PORT_E_MISSING, 21,
                   "thruster[0].direction_deg: missing");
}

static void test_vessel_load__nan_and_inf_are_refused(void **state)
{
    (void)state;
    expect_refusal("nan", edit(kBase, "max_thrust_fwd_N = 2000.0", "max_thrust_fwd_N = nan"),
                   HF_PORT_E_RANGE, 38, "thruster[1].max_thrust_fwd_N: must be finite (got nan)");
    expect_refusal("inf", edit(kBase, "[1000.0, 1500.0, 8000.0]", "[1000.0, -inf, 8000.0]"),
                   HF_PORT_E_RANGE, 6, "vessel.mass_diag: element 1 must be finite (got inf)");
    expect_refusal("inf_pos", edit(kBase, "[-4.0, 0.0, 1.0]", "[-4.0, 0.0, inf]"), HF_PORT_E_RANGE,
                   37, "thruster[1].position_m: element 2 must be finite");
}

static void test_vessel_load__negative_max_thrust_is_refused(void **state)
{
    (void)state;
    expect_refusal("neg_rev", edit(kBase, "max_thrust_rev_N = 800.0", "max_thrust_rev_N = -800.0"),
                   HF_PORT_E_RANGE, 28, "thruster[0].max_thrust_rev_N: must be >= 0 (got -800)");
    expect_refusal("zero_fwd", edit(kBase, "max_thrust_fwd_N = 1000.0", "max_thrust_fwd_N = 0"),
                   HF_PORT_E_RANGE, 27, "thruster[0].max_thrust_fwd_N: must be > 0 (got 0)");
}

static void test_vessel_load__unknown_type_or_method_is_refused(void **state)
{
    (void)state;
    expect_refusal("type", edit(kBase, "type = \"azimuth\"", "type = \"azimut\""), HF_PORT_E_CONFIG,
                   36, "thruster[1].type: unknown thruster type \"azimut\"");
    expect_refusal("method", edit(kBase, "\"minpower\"", "\"min-power\""), HF_PORT_E_CONFIG, 4,
                   "vessel.allocation: unknown method \"min-power\"");
}

static void test_vessel_load__duplicate_id_is_refused(void **state)
{
    (void)state;
    expect_refusal("dup", edit(kBase, "id = 2\n", "id = 1\n"), HF_PORT_E_CONFIG, 34,
                   "thruster[1].id: duplicate id 1 (also thruster[0], line 22)");
}

static void test_vessel_load__too_many_thrusters_is_refused(void **state)
{
    (void)state;
    static char text[16384];
    size_t n = (size_t)snprintf(text, sizeof text, "%s", kBase);
    for (int i = 3; i <= HF_MAX_THRUSTERS + 1; ++i) {
        n += (size_t)snprintf(text + n, sizeof text - n,
                              "[[thruster]]\nid = %d\nname = \"t%d\"\ntype = \"tunnel\"\n"
                              "position_m = [0.0, 0.0, 0.0]\ndirection_deg = 90.0\n"
                              "max_thrust_fwd_N = 1.0\nmax_thrust_rev_N = 1.0\n"
                              "thrust_coeff_N_s2 = 1.0\nspeed_rate_rpm_s = 1.0\n"
                              "time_const_s = 1.0\npower_group = %d\n",
                              i, i, i);
    }
    char msg[80];
    (void)snprintf(msg, sizeof msg, "too many thrusters: %d, at most HF_MAX_THRUSTERS = %d",
                   HF_MAX_THRUSTERS + 1, HF_MAX_THRUSTERS);
    /* Thruster HF_MAX_THRUSTERS + 1 starts 46 + 12 (HF_MAX_THRUSTERS - 2) + 1 lines in. */
    expect_refusal("many", text, HF_PORT_E_CAPACITY, 46U + 12U * (HF_MAX_THRUSTERS - 2U) + 1U, msg);
}

static void test_vessel_load__angle_min_above_max_is_refused(void **state)
{
    (void)state;
    const char *t = edit(kBase, "angle_min_deg = -180.0", "angle_min_deg = 90.0");
    t = edit(t, "angle_max_deg = 180.0", "angle_max_deg = 45.0");
    expect_refusal("angles", t, HF_PORT_E_RANGE, 42,
                   "thruster[1].angle_max_deg: angle_min_deg (90) > angle_max_deg (45)");
    /* A rudder must stay within (-90, 90) deg and contain 0. */
    expect_refusal("rudder", edit(kBase, "type = \"azimuth\"", "type = \"main_rudder\""),
                   HF_PORT_E_RANGE, 42, "rudder limits [-180, 180] deg must contain 0");
    expect_refusal("rate", edit(kBase, "angle_rate_deg_s = 10.0", "angle_rate_deg_s = 0.0"),
                   HF_PORT_E_RANGE, 43, "thruster[1].angle_rate_deg_s: must be > 0");
}

static void test_vessel_load__non_positive_coefficients_are_refused(void **state)
{
    (void)state;
    expect_refusal("k", edit(kBase, "thrust_coeff_N_s2 = 3.0", "thrust_coeff_N_s2 = 0.0"),
                   HF_PORT_E_RANGE, 40, "thruster[1].thrust_coeff_N_s2: must be > 0 (got 0)");
    expect_refusal("mass", edit(kBase, "[1000.0, 1500.0, 8000.0]", "[1000.0, 1500.0, -1.0]"),
                   HF_PORT_E_RANGE, 6, "vessel.mass_diag: element 2 must be > 0");
    expect_refusal("ti", edit(kBase, "ti_s = 10.0", "ti_s = 0.0"), HF_PORT_E_RANGE, 12,
                   "control.ti_s: must be > 0");
    expect_refusal("zeta", edit(kBase, "wave_damping = 0.1", "wave_damping = 1.5"), HF_PORT_E_RANGE,
                   20, "estimator.wave_damping: must be in [0, 1]");
    expect_refusal("srate",
                   edit(kBase, "speed_rate_rpm_s = 10.0\ntime_const_s = 1.0",
                        "speed_rate_rpm_s = -1.0\ntime_const_s = 1.0"),
                   HF_PORT_E_RANGE, 30, "thruster[0].speed_rate_rpm_s: must be > 0");
}

static void test_vessel_load__layout_without_rank_3_is_refused(void **state)
{
    (void)state;
    /* Bow tunnel turned to push forward: X from both, Y and N only through the azimuth's fy. */
    expect_refusal("rank", edit(kBase, "direction_deg = 90.0", "direction_deg = 0.0"),
                   HF_PORT_E_UNDERACTUATED, 0, "rank of T over all 3 columns is 2 < 3");
}

static void test_vessel_load__unknown_key_or_table_is_refused(void **state)
{
    (void)state;
    expect_refusal("key", edit(kBase, "ti_s = 10.0", "ti_sec = 10.0"), HF_PORT_E_CONFIG, 12,
                   "control.ti_sec: unknown key");
    expect_refusal("thr_key", edit(kBase, "power_group = 2\n", "power_group = 2\nnmae = \"x\"\n"),
                   HF_PORT_E_CONFIG, 47, "thruster[1].nmae: unknown key");
    char text[8192];
    (void)snprintf(text, sizeof text, "%s[vessle]\nx = 1\n", kBase);
    expect_refusal("table", text, HF_PORT_E_CONFIG, 47, "vessle: unknown table");
    (void)snprintf(text, sizeof text, "foo = 1\n%s", kBase);
    expect_refusal("top", text, HF_PORT_E_CONFIG, 1, "foo: unknown top-level key");
    expect_refusal("not_apply",
                   edit(kBase, "type = \"tunnel\"\n", "type = \"tunnel\"\nangle_min_deg = 0.0\n"),
                   HF_PORT_E_CONFIG, 25, "thruster[0].angle_min_deg: does not apply");
    (void)snprintf(text, sizeof text, "%s[vessel.extra]\nx = 1\n", kBase);
    expect_refusal("subtable", text, HF_PORT_E_CONFIG, 47, "vessel.extra: unknown table");
}

static void test_vessel_load__wrong_types_and_shapes_are_refused(void **state)
{
    (void)state;
    expect_refusal("str", edit(kBase, "length_m = 10.0", "length_m = \"10\""), HF_PORT_E_TYPE, 3,
                   "vessel.length_m: must be a number, not a string");
    expect_refusal("len", edit(kBase, "[0.0, 0.0]", "[0.0]"), HF_PORT_E_TYPE, 5,
                   "vessel.control_point_m: must have 2 elements (got 1)");
    expect_refusal("int", edit(kBase, "id = 1\n", "id = 1.0\n"), HF_PORT_E_TYPE, 22,
                   "thruster[0].id: must be an integer, not a float");
    expect_refusal("neg_id", edit(kBase, "id = 1\n", "id = -1\n"), HF_PORT_E_RANGE, 22,
                   "thruster[0].id: must be in 0..");
    expect_refusal("longname", edit(kBase, "\"bow tunnel\"", "\"a thruster name far too long\""),
                   HF_PORT_E_RANGE, 23, "thruster[0].name: must have 1..23 characters");
    expect_refusal("arr", edit(kBase, "kd = [2.0, 2.0, 2.0]", "kd = 2.0"), HF_PORT_E_TYPE, 10,
                   "control.kd: must be an array of 3 numbers, not a float");
}

/// The optional EKF noise levels and bias feed-forward: absent = 0 / false (the core's
/// defaults), present = SI values (deg -> rad), strictly checked (finite, > 0, 3 numbers, bool).
static void test_vessel_load__optional_noise_levels_and_bias_feedforward(void **state)
{
    (void)state;
    char path[512];
    write_file("noise_absent", kBase, path, sizeof path);
    memset(&g_v, 0x5a, sizeof g_v);
    assert_int_equal(hf_vessel_load(path, &g_v, g_err, sizeof g_err), HF_PORT_OK);
    for (int j = 0; j < 3; ++j) {
        assert_true(g_v.meas_std[j] == HF_R(0.0));
        assert_true(g_v.wave_std[j] == HF_R(0.0));
    }
    assert_false(g_v.bias_feedforward);

    const char *text = edit(kBase, "wave_damping = 0.1\n",
                            "wave_damping = 0.1\nmeas_std = [0.2, 0.4, 0.25]\n"
                            "wave_std = [1.5, 2.5, 3.0]\n");
    text = edit(text, "ti_s = 10.0\n", "ti_s = 10.0\nbias_feedforward = true\n");
    write_file("noise_set", text, path, sizeof path);
    assert_int_equal(hf_vessel_load(path, &g_v, g_err, sizeof g_err), HF_PORT_OK);
    assert_near_rel((double)g_v.meas_std[0], 0.2);
    assert_near_rel((double)g_v.meas_std[1], 0.4);
    assert_near_rel((double)g_v.meas_std[2], 0.25 * PI / 180.0);
    assert_near_rel((double)g_v.wave_std[0], 1.5);
    assert_near_rel((double)g_v.wave_std[1], 2.5);
    assert_near_rel((double)g_v.wave_std[2], 3.0 * PI / 180.0);
    assert_true(g_v.bias_feedforward);

    expect_refusal(
        "meas_zero",
        edit(kBase, "wave_damping = 0.1\n", "wave_damping = 0.1\nmeas_std = [0.2, 0.0, 1.0]\n"),
        HF_PORT_E_RANGE, 21, "estimator.meas_std: element 1 must be > 0 (got 0)");
    expect_refusal(
        "wave_neg",
        edit(kBase, "wave_damping = 0.1\n", "wave_damping = 0.1\nwave_std = [0.2, 0.3, -1.0]\n"),
        HF_PORT_E_RANGE, 21, "estimator.wave_std: element 2 must be > 0 (got -1)");
    expect_refusal(
        "meas_nan",
        edit(kBase, "wave_damping = 0.1\n", "wave_damping = 0.1\nmeas_std = [nan, 0.3, 1.0]\n"),
        HF_PORT_E_RANGE, 21, "estimator.meas_std: element 0 must be finite (got nan)");
    expect_refusal(
        "wave_len",
        edit(kBase, "wave_damping = 0.1\n", "wave_damping = 0.1\nwave_std = [0.2, 0.3]\n"),
        HF_PORT_E_TYPE, 21, "estimator.wave_std: must have 3 elements (got 2)");
    expect_refusal("bff_type", edit(kBase, "ti_s = 10.0\n", "ti_s = 10.0\nbias_feedforward = 1\n"),
                   HF_PORT_E_TYPE, 13,
                   "control.bias_feedforward: must be true or false, not a integer");
}

static void test_vessel_load__syntax_errors_carry_file_and_line(void **state)
{
    (void)state;
    expect_refusal("syntax", edit(kBase, "length_m = 10.0", "length_m = 10.0.0"), HF_PORT_E_SYNTAX,
                   3, "'10.0.0' is not a valid number");
    expect_refusal("syntax2", edit(kBase, "[guidance]", "[guidance"), HF_PORT_E_SYNTAX, 13,
                   "expected ']' to close the table header");
}

static void test_vessel_load__depth_loop_needs_gains_and_a_vertical_thruster(void **state)
{
    (void)state;
    char text[8192];
    (void)snprintf(text, sizeof text, "%s[depth]\nenabled = true\n", kBase);
    expect_refusal("depth_missing", text, HF_PORT_E_MISSING, 47, "depth.kp_N_m: missing");
    (void)snprintf(text, sizeof text,
                   "%s[depth]\nenabled = true\nkp_N_m = 1.0\nkd_N_s_m = 1.0\nki_N_m_s = 0.0\n"
                   "mass_kg = 1.0\ndamp_N_s_m = 1.0\nmax_speed_m_s = 0.1\n",
                   kBase);
    expect_refusal("depth_vert", text, HF_PORT_E_CONFIG, 48,
                   "depth.enabled: true needs at least one thruster of type \"vertical\"");
    (void)snprintf(text, sizeof text, "%s[depth]\nenabled = 1\n", kBase);
    expect_refusal("depth_type", text, HF_PORT_E_TYPE, 48, "depth.enabled: must be true or false");
    /* Disabled: gains may be absent. */
    char path[512];
    (void)snprintf(text, sizeof text, "%s[depth]\nenabled = false\n", kBase);
    write_file("depth_off", text, path, sizeof path);
    assert_int_equal(hf_vessel_load(path, &g_v, g_err, sizeof g_err), HF_PORT_OK);
    assert_false(g_v.depth.enabled);
}

static void test_vessel_load__plant_tables_are_skipped(void **state)
{
    (void)state;
    char text[8192], path[512];
    (void)snprintf(text, sizeof text,
                   "%s[plant]\nanything = 1\n[plant.env]\nfoo = \"bar\"\n[[plant.wave]]\n"
                   "hs = 1.0\n[[plant.wave]]\nhs = nan\n",
                   kBase);
    write_file("plant", text, path, sizeof path);
    const hf_port_status_t st = hf_vessel_load(path, &g_v, g_err, sizeof g_err);
    if (st != HF_PORT_OK) {
        print_error("%s\n", g_err);
    }
    assert_int_equal(st, HF_PORT_OK);
    assert_int_equal(g_v.n_thrusters, 2);
}

/// The plant-only keys of the controller's tables are accepted by name and not read (the plant
/// checks them); the rest of those tables stays strict: a misspelt plant key is still refused.
static void test_vessel_load__plant_only_keys_are_accepted_but_not_read(void **state)
{
    (void)state;
    char path[512];
    const char *t =
        edit(kBase, "length_m = 10.0\n",
             "length_m = 10.0\nbeam_m = 4.0\ndraft_m = \"deep\"\ndisplacement_m3 = nan\n"
             "block_coeff = 7.0\n");
    write_file("plant_keys", t, path, sizeof path);
    static hf_vessel_t with, without;
    assert_int_equal(hf_vessel_load(path, &with, g_err, sizeof g_err), HF_PORT_OK);
    write_file("plant_keys_base", kBase, path, sizeof path);
    assert_int_equal(hf_vessel_load(path, &without, g_err, sizeof g_err), HF_PORT_OK);
    assert_memory_equal(&with, &without, sizeof with);

    expect_refusal("plant_key_typo",
                   edit(kBase, "length_m = 10.0\n", "length_m = 10.0\nbeam = 4.0\n"),
                   HF_PORT_E_CONFIG, 4, "vessel.beam: unknown key");
}

static void test_vessel_load__table_kinds_must_match(void **state)
{
    (void)state;
    expect_refusal("aot_vessel", edit(kBase, "[vessel]\n", "[[vessel]]\n"), HF_PORT_E_CONFIG, 1,
                   "vessel: must be a [table], not an [[array of tables]]");
    const char *t = edit(kBase, "[[thruster]]\nid = 1\n", "[thruster]\nid = 1\n");
    t = edit(t, "[[thruster]]\nid = 2\n", "[thruster2]\nid = 2\n");
    expect_refusal("plain_thruster", t, HF_PORT_E_CONFIG, 21,
                   "thruster: must be an [[array of tables]]");
    char text[sizeof kBase];
    const size_t head = (size_t)(strstr(kBase, "[[thruster]]") - kBase);
    memcpy(text, kBase, head);
    text[head] = '\0';
    expect_refusal("no_thrusters", text, HF_PORT_E_MISSING, 0, "thruster: no [[thruster]] entries");
}

static void test_vessel_load__from_parsed_document_equals_load(void **state)
{
    (void)state;
    static hf_toml_doc_t doc;
    static hf_vessel_t a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    assert_int_equal(hf_toml_load(&doc, VESSELS "shuttle_tanker.toml", g_err, sizeof g_err),
                     HF_PORT_OK);
    assert_int_equal(hf_vessel_from_toml(&doc, &a, g_err, sizeof g_err), HF_PORT_OK);
    assert_int_equal(hf_vessel_load(VESSELS "shuttle_tanker.toml", &b, g_err, sizeof g_err),
                     HF_PORT_OK);
    assert_memory_equal(&a, &b, sizeof a);
    /* The allocation-method names round-trip. */
    assert_string_equal(hf_alloc_method_str(HF_ALLOC_WALSH), "walsh");
    assert_string_equal(hf_alloc_method_str(HF_ALLOC_MINPOWER), "minpower");
    assert_string_equal(hf_alloc_method_str(HF_ALLOC_AUTO), "auto");
}

/// A file that cannot be read is an I/O error with the path and the reason, never HF_PORT_E_ARG
/// (which is kept for NULL arguments); the parser's own status comes through unchanged.
static void test_vessel_load__unreadable_file_is_an_io_error_not_an_argument_error(void **state)
{
    (void)state;
    assert_int_equal(hf_vessel_load("/nonexistent/v.toml", &g_v, g_err, sizeof g_err),
                     HF_PORT_E_IO);
    assert_non_null(strstr(g_err, "/nonexistent/v.toml: cannot open"));
    /* A directory opens but cannot be read. */
    assert_int_equal(hf_vessel_load(g_dir, &g_v, g_err, sizeof g_err), HF_PORT_E_IO);
    assert_non_null(strstr(g_err, "read error"));
    /* NULL error buffer is allowed */
    assert_int_equal(hf_vessel_load("/nonexistent/v.toml", &g_v, NULL, 0), HF_PORT_E_IO);

    assert_int_equal(hf_vessel_load(NULL, &g_v, g_err, sizeof g_err), HF_PORT_E_ARG);
    assert_non_null(strstr(g_err, "NULL argument"));
    assert_int_equal(hf_vessel_load(VESSELS "rov_ukwial.toml", NULL, g_err, sizeof g_err),
                     HF_PORT_E_ARG);
    assert_int_equal(hf_vessel_from_toml(NULL, &g_v, g_err, sizeof g_err), HF_PORT_E_ARG);
    static hf_toml_doc_t doc;
    assert_int_equal(hf_toml_parse(&doc, "", 0, "empty.toml", g_err, sizeof g_err), HF_PORT_OK);
    assert_int_equal(hf_vessel_from_toml(&doc, NULL, g_err, sizeof g_err), HF_PORT_E_ARG);
    /* An empty document is not an argument error either: the first missing table is named. */
    assert_int_equal(hf_vessel_from_toml(&doc, &g_v, g_err, sizeof g_err), HF_PORT_E_MISSING);
    assert_string_equal(g_err, "empty.toml: vessel: missing table [vessel]");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vessel_load__base_fixture_is_valid),
        cmocka_unit_test(test_vessel_load__shuttle_tanker_has_the_dp_tanker_values_in_si),
        cmocka_unit_test(test_vessel_load__rov_has_a_walsh_x_layout_and_depth_loop),
        cmocka_unit_test(test_vessel_load__missing_field_is_named),
        cmocka_unit_test(test_vessel_load__nan_and_inf_are_refused),
        cmocka_unit_test(test_vessel_load__negative_max_thrust_is_refused),
        cmocka_unit_test(test_vessel_load__unknown_type_or_method_is_refused),
        cmocka_unit_test(test_vessel_load__duplicate_id_is_refused),
        cmocka_unit_test(test_vessel_load__too_many_thrusters_is_refused),
        cmocka_unit_test(test_vessel_load__angle_min_above_max_is_refused),
        cmocka_unit_test(test_vessel_load__non_positive_coefficients_are_refused),
        cmocka_unit_test(test_vessel_load__layout_without_rank_3_is_refused),
        cmocka_unit_test(test_vessel_load__unknown_key_or_table_is_refused),
        cmocka_unit_test(test_vessel_load__wrong_types_and_shapes_are_refused),
        cmocka_unit_test(test_vessel_load__optional_noise_levels_and_bias_feedforward),
        cmocka_unit_test(test_vessel_load__syntax_errors_carry_file_and_line),
        cmocka_unit_test(test_vessel_load__depth_loop_needs_gains_and_a_vertical_thruster),
        cmocka_unit_test(test_vessel_load__plant_tables_are_skipped),
        cmocka_unit_test(test_vessel_load__plant_only_keys_are_accepted_but_not_read),
        cmocka_unit_test(test_vessel_load__table_kinds_must_match),
        cmocka_unit_test(test_vessel_load__from_parsed_document_equals_load),
        cmocka_unit_test(test_vessel_load__unreadable_file_is_an_io_error_not_an_argument_error),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
