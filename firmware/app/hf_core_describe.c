/// @file hf_core_describe.c
/// `hf-core describe`: what the core makes of a vessel file (schema in docs/hf-core.md).
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hf_alloc.h"
#include "hf_core_cmds.h"
#include "hf_core_json.h"
#include "hf_ekf.h"
#include "hf_geometry.h"
#include "hf_vessel_load.h"

#define RAD2DEG (180.0 / 3.14159265358979323846)

static const char *const k_help =
    "usage: hf-core describe --vessel FILE [--json]\n"
    "  Print the configuration matrix T (3 x m, rows X N, Y N, N N m; one column per\n"
    "  tunnel/fixed thruster, two (fx, fy) per azimuth or main propeller with rudder), the\n"
    "  weights W_jj = 1 / max_thrust_fwd_N^2 of each column's thruster, the limits, the\n"
    "  thrusters and their power groups. --json: stable JSON (docs/hf-core.md), else text.\n";

/// Box bounds of a generalised thrust (docs/hf-core.md, "bound_N").
static void col_bounds(const hf_thruster_cfg_t *th, uint32_t kind, double *lo, double *hi)
{
    const double fwd = (double)th->max_fwd_N;
    const double rev = (double)th->max_rev_N;
    if (kind == HF_COL_AXIAL) {
        *lo = -rev;
        *hi = fwd;
    } else if (th->type == HF_THR_MAIN_RUDDER) {
        if (kind == HF_COL_FX) {
            *lo = -rev;
            *hi = fwd;
        } else {
            /* fy = F sin(rudder): bounded by the rudder limits at full forward thrust. */
            const double smin = sin((double)th->angle_min_rad);
            const double smax = sin((double)th->angle_max_rad);
            *lo = fwd * (smin < 0.0 ? smin : 0.0);
            *hi = fwd * (smax > 0.0 ? smax : 0.0);
        }
    } else {
        /* Azimuth: |(fx, fy)| <= fwd (reverse rating irrelevant once it can turn). */
        *lo = -fwd;
        *hi = fwd;
    }
}

static void json_thruster(hf_json_t *j, const hf_vessel_t *v, const hf_cfgmat_t *cm, uint32_t i)
{
    const hf_thruster_cfg_t *th = &v->thr[i];
    const bool rotating = th->type == HF_THR_AZIMUTH || th->type == HF_THR_MAIN_RUDDER;
    hf_json_begin_object(j);
    hf_json_key(j, "index");
    hf_json_int(j, (long long)i);
    hf_json_key(j, "id");
    hf_json_int(j, th->id);
    hf_json_key(j, "name");
    hf_json_str(j, th->name);
    hf_json_key(j, "type");
    hf_json_str(j, hf_thruster_type_str(th->type));
    hf_json_key(j, "position_m");
    const double pos[3] = {(double)th->x_m, (double)th->y_m, (double)th->z_m};
    hf_json_num_array(j, pos, 3);
    hf_json_key(j, "direction_deg");
    hf_json_num(j, (double)th->direction_rad * RAD2DEG);
    hf_json_key(j, "max_thrust_fwd_N");
    hf_json_num(j, (double)th->max_fwd_N);
    hf_json_key(j, "max_thrust_rev_N");
    hf_json_num(j, (double)th->max_rev_N);
    hf_json_key(j, "thrust_coeff_N_s2");
    hf_json_num(j, (double)th->k_thrust_N_s2);
    hf_json_key(j, "angle_min_deg");
    rotating ? hf_json_num(j, (double)th->angle_min_rad * RAD2DEG) : hf_json_null(j);
    hf_json_key(j, "angle_max_deg");
    rotating ? hf_json_num(j, (double)th->angle_max_rad * RAD2DEG) : hf_json_null(j);
    hf_json_key(j, "angle_rate_deg_s");
    rotating ? hf_json_num(j, (double)th->angle_rate_rad_s * RAD2DEG) : hf_json_null(j);
    hf_json_key(j, "speed_rate_rpm_s");
    hf_json_num(j, (double)th->speed_rate_rps_s * 60.0);
    hf_json_key(j, "time_const_s");
    hf_json_num(j, (double)th->time_const_s);
    hf_json_key(j, "power_group");
    hf_json_int(j, th->power_group);
    hf_json_key(j, "columns");
    hf_json_begin_array(j);
    for (uint32_t c = 0; c < cm->thr_ncol[i]; ++c) {
        hf_json_int(j, (long long)cm->thr_col[i] + (long long)c);
    }
    hf_json_end_array(j);
    hf_json_end_object(j);
}

static void json_describe(const char *path, const hf_vessel_t *v, const hf_cfgmat_t *cm)
{
    hf_json_t j;
    char label[64];
    hf_json_init(&j, stdout);
    hf_json_begin_object(&j);
    hf_json_key(&j, "schema");
    hf_json_str(&j, "holdfast.describe/1");
    hf_json_key(&j, "file");
    hf_json_str(&j, path);

    hf_json_key(&j, "vessel");
    hf_json_begin_object(&j);
    hf_json_key(&j, "name");
    hf_json_str(&j, v->name);
    hf_json_key(&j, "allocation");
    hf_json_str(&j, hf_alloc_method_str(v->alloc_method));
    /* The method hf_alloc_init chooses for the file's setting (auto resolved). */
    static hf_alloc_t in_use;
    hf_alloc_config_t acfg;
    hf_alloc_config_default(&acfg);
    acfg.method = v->alloc_method;
    const hf_status_t ust = hf_alloc_init(&in_use, v, &acfg);
    hf_json_key(&j, "allocation_in_use");
    hf_json_str(&j, ust != HF_OK                      ? hf_status_str(ust)
                    : in_use.method == HF_ALLOC_WALSH ? "walsh"
                                                      : "minpower");
    hf_json_key(&j, "length_m");
    hf_json_num(&j, (double)v->length_m);
    hf_json_key(&j, "control_point_m");
    const double cp[2] = {(double)v->control_point_m[0], (double)v->control_point_m[1]};
    hf_json_num_array(&j, cp, 2);
    double a[3];
    for (int k = 0; k < 3; ++k) {
        a[k] = (double)v->mass_diag[k];
    }
    hf_json_key(&j, "mass_diag");
    hf_json_num_array(&j, a, 3);
    for (int k = 0; k < 3; ++k) {
        a[k] = (double)v->damp_lin[k];
    }
    hf_json_key(&j, "damp_lin");
    hf_json_num_array(&j, a, 3);
    hf_json_end_object(&j);

    hf_json_key(&j, "n_thrusters");
    hf_json_int(&j, (long long)v->n_thrusters);
    hf_json_key(&j, "thrusters");
    hf_json_begin_array(&j);
    for (uint32_t i = 0; i < v->n_thrusters; ++i) {
        json_thruster(&j, v, cm, i);
    }
    hf_json_end_array(&j);

    /* Power groups in ascending order of group number. */
    hf_json_key(&j, "power_groups");
    hf_json_begin_array(&j);
    int64_t last = -1;
    for (;;) {
        int64_t next = INT64_MAX;
        for (uint32_t i = 0; i < v->n_thrusters; ++i) {
            if (v->thr[i].power_group > last && v->thr[i].power_group < next) {
                next = v->thr[i].power_group;
            }
        }
        if (next == INT64_MAX) {
            break;
        }
        hf_json_begin_object(&j);
        hf_json_key(&j, "group");
        hf_json_int(&j, (long long)next);
        hf_json_key(&j, "thruster_ids");
        hf_json_begin_array(&j);
        for (uint32_t i = 0; i < v->n_thrusters; ++i) {
            if (v->thr[i].power_group == next) {
                hf_json_int(&j, v->thr[i].id);
            }
        }
        hf_json_end_array(&j);
        hf_json_end_object(&j);
        last = next;
    }
    hf_json_end_array(&j);

    hf_json_key(&j, "T");
    hf_json_begin_object(&j);
    hf_json_key(&j, "rows");
    hf_json_begin_array(&j);
    hf_json_str(&j, "X_N");
    hf_json_str(&j, "Y_N");
    hf_json_str(&j, "N_Nm");
    hf_json_end_array(&j);
    hf_json_key(&j, "m");
    hf_json_int(&j, (long long)cm->m);
    hf_json_key(&j, "columns");
    hf_json_begin_array(&j);
    for (uint32_t c = 0; c < cm->m; ++c) {
        const hf_thruster_cfg_t *th = &v->thr[cm->col_thr[c]];
        double lo, hi;
        col_bounds(th, cm->col_kind[c], &lo, &hi);
        hf_core_col_label(v, cm->col_thr[c], cm->col_kind[c], label, sizeof label);
        hf_json_begin_object(&j);
        hf_json_key(&j, "label");
        hf_json_str(&j, label);
        hf_json_key(&j, "thruster_index");
        hf_json_int(&j, cm->col_thr[c]);
        hf_json_key(&j, "thruster_id");
        hf_json_int(&j, th->id);
        hf_json_key(&j, "kind");
        hf_json_str(&j, cm->col_kind[c] == HF_COL_FX   ? "fx"
                        : cm->col_kind[c] == HF_COL_FY ? "fy"
                                                       : "axial");
        hf_json_key(&j, "bound_N");
        const double b[2] = {lo, hi};
        hf_json_num_array(&j, b, 2);
        hf_json_end_object(&j);
    }
    hf_json_end_array(&j);
    hf_json_key(&j, "matrix");
    hf_json_begin_array(&j);
    for (uint32_t r = 0; r < HF_DOF; ++r) {
        double row[HF_MAX_GEN];
        for (uint32_t c = 0; c < cm->m; ++c) {
            row[c] = (double)cm->t[r][c];
        }
        hf_json_num_array(&j, row, cm->m);
    }
    hf_json_end_array(&j);
    const uint64_t all = cm->m >= 64 ? ~(uint64_t)0 : (((uint64_t)1 << cm->m) - 1U);
    hf_json_key(&j, "rank");
    hf_json_int(&j, (long long)hf_cfgmat_rank(cm, all));
    hf_json_end_object(&j);

    hf_json_key(&j, "W");
    hf_json_begin_object(&j);
    hf_json_key(&j, "definition");
    hf_json_str(&j, "W_jj = 1 / max_thrust_fwd_N^2 of column j's thruster, 1/N^2");
    hf_json_key(&j, "diag");
    double w[HF_MAX_GEN];
    for (uint32_t c = 0; c < cm->m; ++c) {
        const double fwd = (double)v->thr[cm->col_thr[c]].max_fwd_N;
        w[c] = 1.0 / (fwd * fwd);
    }
    hf_json_num_array(&j, w, cm->m);
    hf_json_end_object(&j);

    /* Walsh structure of T (the test hf_alloc_init makes for auto/walsh): which Walsh rows,
     * the scalings q_j. */
    static hf_alloc_t wa;
    hf_alloc_config_default(&acfg); /* method auto: tries Walsh first */
    (void)hf_alloc_init(&wa, v, &acfg);
    const hf_status_t ws = wa.walsh_status;
    const hf_walsh_t *const wp = &wa.u.walsh;
    hf_json_key(&j, "walsh");
    hf_json_begin_object(&j);
    hf_json_key(&j, "structured");
    hf_json_bool(&j, ws == HF_OK);
    hf_json_key(&j, "status");
    hf_json_str(&j, hf_status_str(ws));
    hf_json_key(&j, "rows");
    hf_json_begin_array(&j);
    for (uint32_t r = 0; ws == HF_OK && r < wp->d; ++r) {
        hf_json_int(&j, wp->row[r]);
    }
    hf_json_end_array(&j);
    hf_json_key(&j, "q");
    double q[HF_WALSH_MAX_D];
    for (uint32_t r = 0; ws == HF_OK && r < wp->d; ++r) {
        q[r] = (double)wp->q[r];
    }
    hf_json_num_array(&j, q, ws == HF_OK ? wp->d : 0U);
    hf_json_key(&j, "null_rows");
    hf_json_begin_array(&j);
    for (uint32_t r = 0; ws == HF_OK && r < wp->n - wp->d; ++r) {
        hf_json_int(&j, wp->null_row[r]);
    }
    hf_json_end_array(&j);
    hf_json_end_object(&j);

    hf_json_key(&j, "control");
    hf_json_begin_object(&j);
    for (int k = 0; k < 3; ++k) {
        a[k] = (double)v->gains.kp[k];
    }
    hf_json_key(&j, "kp");
    hf_json_num_array(&j, a, 3);
    for (int k = 0; k < 3; ++k) {
        a[k] = (double)v->gains.kd[k];
    }
    hf_json_key(&j, "kd");
    hf_json_num_array(&j, a, 3);
    for (int k = 0; k < 3; ++k) {
        a[k] = (double)v->gains.ki[k];
    }
    hf_json_key(&j, "ki");
    hf_json_num_array(&j, a, 3);
    hf_json_key(&j, "ti_s");
    hf_json_num(&j, (double)v->gains.ti_s);
    hf_json_key(&j, "bias_feedforward");
    hf_json_bool(&j, v->bias_feedforward);
    hf_json_end_object(&j);

    hf_json_key(&j, "guidance");
    hf_json_begin_object(&j);
    hf_json_key(&j, "max_speed");
    const double ms[3] = {(double)v->max_speed[0], (double)v->max_speed[1],
                          (double)v->max_speed[2]};
    hf_json_num_array(&j, ms, 3);
    hf_json_key(&j, "max_accel");
    const double ma[3] = {(double)v->max_accel[0], (double)v->max_accel[1],
                          (double)v->max_accel[2]};
    hf_json_num_array(&j, ma, 3);
    hf_json_end_object(&j);

    hf_json_key(&j, "estimator");
    hf_json_begin_object(&j);
    hf_json_key(&j, "wave_peak_period_s");
    hf_json_num(&j, (double)v->wave_peak_period_s);
    hf_json_key(&j, "wave_damping");
    hf_json_num(&j, (double)v->wave_damping);
    /* The noise levels the EKF uses: the vessel file's, else hf_ekf_config_default's. */
    hf_ekf_config_t ec;
    (void)hf_ekf_config_default(&ec, v, HF_R(0.1));
    for (int k = 0; k < 3; ++k) {
        a[k] = (double)ec.meas_std[k];
    }
    hf_json_key(&j, "meas_std");
    hf_json_num_array(&j, a, 3);
    for (int k = 0; k < 3; ++k) {
        a[k] = (double)ec.wave_std[k];
    }
    hf_json_key(&j, "wave_std");
    hf_json_num_array(&j, a, 3);
    hf_json_end_object(&j);

    hf_json_key(&j, "depth");
    hf_json_begin_object(&j);
    hf_json_key(&j, "enabled");
    hf_json_bool(&j, v->depth.enabled);
    hf_json_key(&j, "kp_N_m");
    hf_json_num(&j, (double)v->depth.kp_N_m);
    hf_json_key(&j, "kd_N_s_m");
    hf_json_num(&j, (double)v->depth.kd_N_s_m);
    hf_json_key(&j, "ki_N_m_s");
    hf_json_num(&j, (double)v->depth.ki_N_m_s);
    hf_json_key(&j, "mass_kg");
    hf_json_num(&j, (double)v->depth.mass_kg);
    hf_json_key(&j, "damp_N_s_m");
    hf_json_num(&j, (double)v->depth.damp_N_s_m);
    hf_json_key(&j, "max_speed_m_s");
    hf_json_num(&j, (double)v->depth.max_speed_m_s);
    hf_json_end_object(&j);

    hf_json_end_object(&j);
    (void)hf_json_finish(&j);
}

static void text_describe(const hf_vessel_t *v, const hf_cfgmat_t *cm)
{
    char label[64];
    (void)printf("vessel %s: %u thrusters, %u columns, allocation %s\n", v->name,
                 (unsigned)v->n_thrusters, (unsigned)cm->m, hf_alloc_method_str(v->alloc_method));
    (void)printf("%-4s %-24s %-12s %4s %12s %12s\n", "id", "name", "type", "grp", "fwd_N", "rev_N");
    for (uint32_t i = 0; i < v->n_thrusters; ++i) {
        const hf_thruster_cfg_t *th = &v->thr[i];
        (void)printf("%-4d %-24s %-12s %4d %12.1f %12.1f\n", (int)th->id, th->name,
                     hf_thruster_type_str(th->type), (int)th->power_group, (double)th->max_fwd_N,
                     (double)th->max_rev_N);
    }
    (void)printf("\nT (rows X N, Y N, N N m):\n");
    for (uint32_t c = 0; c < cm->m; ++c) {
        hf_core_col_label(v, cm->col_thr[c], cm->col_kind[c], label, sizeof label);
        (void)printf("  %-30s %12.6g %12.6g %12.6g\n", label, (double)cm->t[0][c],
                     (double)cm->t[1][c], (double)cm->t[2][c]);
    }
}

int hf_core_cmd_describe(int argc, char **argv)
{
    const char *cmd = "describe";
    const char *path = NULL;
    bool json = false;
    for (int i = 1; i < argc; ++i) {
        int r;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            (void)fputs(k_help, stdout);
            return HF_CORE_EXIT_OK;
        } else if (strcmp(argv[i], "--json") == 0) {
            json = true;
        } else if ((r = hf_core_opt_once(cmd, argc, argv, &i, "--vessel", &path)) != 0) {
            if (r < 0) {
                return HF_CORE_EXIT_USAGE;
            }
        } else {
            return hf_core_usage_error(cmd, "unknown argument '%s'", argv[i]);
        }
    }
    if (path == NULL) {
        return hf_core_usage_error(cmd, "--vessel FILE is required");
    }
    static hf_vessel_t v;
    int rc = hf_core_load_vessel(cmd, path, &v);
    if (rc != HF_CORE_EXIT_OK) {
        return rc;
    }
    static hf_cfgmat_t cm;
    const hf_status_t st = hf_cfgmat_build(&cm, &v);
    if (st != HF_OK) {
        (void)fprintf(stderr, "hf-core %s: %s: cannot build T: %s\n", cmd, path, hf_status_str(st));
        return HF_CORE_EXIT_BAD_FILE;
    }
    if (json) {
        json_describe(path, &v, &cm);
    } else {
        text_describe(&v, &cm);
    }
    if (fflush(stdout) != 0) {
        (void)fprintf(stderr, "hf-core %s: write error on stdout\n", cmd);
        return HF_CORE_EXIT_BAD_FILE;
    }
    return HF_CORE_EXIT_OK;
}
