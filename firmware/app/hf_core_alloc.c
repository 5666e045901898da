/// @file hf_core_alloc.c
/// `hf-core alloc`: one thrust allocation through hf_alloc.h (Walsh or minimum power, mapped to
/// per-thruster commands). Schema in docs/hf-core.md.
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hf_core_cmds.h"
#include "hf_alloc.h"
#include "hf_core_json.h"
#include "hf_geometry.h"
#include "hf_vessel_load.h"

#define RAD2DEG (180.0 / 3.14159265358979323846)

static const char *const k_help =
    "usage: hf-core alloc --vessel FILE --tau X,Y,N [--failed ID,ID..] [--failed-group G,..]\n"
    "                     [--method walsh|minpower] [--json]\n"
    "  Allocate the body-frame demand tau (X N, Y N, N N m) over the horizontal thrusters.\n"
    "  --failed: thruster ids taken out; --failed-group: power groups taken out (all their\n"
    "  thrusters). --method: default is the vessel file's allocation (auto: Walsh when T has\n"
    "  the Walsh structure, minimum-power otherwise). Prints the generalised thrusts f in T's\n"
    "  column order, per-thruster thrust, angle and rpm, the achieved tau, the cost f^T W f\n"
    "  (W_jj = 1/max_thrust_fwd_N^2), saturation flags and a status. Exit 0 also when the\n"
    "  demand saturates (see \"status\"); 1 for a bad file or a method the vessel cannot use.\n";

/// Everything one allocation produces, in SI (the allocation itself through hf_alloc.h).
typedef struct {
    const char *method;
    uint32_t m;
    const hf_real_t *f;
    double tau_achieved[HF_DOF];
    double cost;
    const char *status;
    const char *flag_names[HF_ALLOC_FLAG_COUNT];
    uint32_t n_flags;
} alloc_result_t;

/// One allocation of tau over the thrusters not in failed_thr by the method (hf_alloc.h: the
/// method choice, the status and the flag names are the facade's). Returns HF_OK or the init
/// error (HF_E_NOT_WALSH for --method walsh on a layout without the structure, ...).
static hf_status_t run_alloc(const hf_vessel_t *v, hf_alloc_method_t method,
                             hf_thr_mask_t failed_thr, const hf_real_t tau[HF_DOF],
                             alloc_result_t *r, const hf_alloc_output_t **ao, bool *walsh_refused)
{
    static hf_alloc_t a;
    static hf_alloc_output_t out;
    hf_alloc_config_t cfg;
    hf_alloc_config_default(&cfg);
    cfg.method = method;
    const hf_status_t st = hf_alloc_init(&a, v, &cfg);
    if (st != HF_OK) {
        *walsh_refused = method == HF_ALLOC_WALSH && a.walsh_status != HF_OK;
        return st;
    }
    const hf_thr_mask_t all =
        v->n_thrusters >= 32U ? ~(hf_thr_mask_t)0 : (((hf_thr_mask_t)1U << v->n_thrusters) - 1U);
    const hf_alloc_input_t in = {{tau[0], tau[1], tau[2]}, all & ~failed_thr, NULL};
    hf_alloc_step(&a, &in, &out);
    r->method = a.method == HF_ALLOC_WALSH ? "walsh" : "minpower";
    r->m = out.m;
    r->f = out.f;
    r->status = hf_alloc_status_str(out.status);
    for (uint32_t k = 0; k < HF_ALLOC_FLAG_COUNT; ++k) {
        if (((out.flags >> k) & 1U) != 0U) {
            r->flag_names[r->n_flags++] = hf_alloc_flag_str(k);
        }
    }
    *ao = &out;
    return HF_OK;
}

/// tau = T f and cost f^T W f (W_jj = 1 / max_fwd^2 of the column's thruster), in double.
static void finish_result(const hf_vessel_t *v, const hf_cfgmat_t *cm, alloc_result_t *r)
{
    r->cost = 0.0;
    for (uint32_t k = 0; k < HF_DOF; ++k) {
        r->tau_achieved[k] = 0.0;
    }
    for (uint32_t j = 0; j < r->m; ++j) {
        const double f = (double)r->f[j];
        const double fwd = (double)v->thr[cm->col_thr[j]].max_fwd_N;
        r->cost += (f / fwd) * (f / fwd);
        for (uint32_t k = 0; k < HF_DOF; ++k) {
            r->tau_achieved[k] += (double)cm->t[k][j] * f;
        }
    }
}

/// The command is at its thrust rating (relative margin 1e-6; float builds 1e-4).
static bool at_limit(const hf_thruster_cfg_t *th, const hf_thr_cmd_t *c)
{
#if HF_REAL_IS_FLOAT
    const double tol = 1e-4;
#else
    const double tol = 1e-6;
#endif
    const double t = (double)c->thrust_N;
    if (t > 0.0) {
        return t >= (double)th->max_fwd_N * (1.0 - tol);
    }
    if (t < 0.0) {
        return -t >= (double)th->max_rev_N * (1.0 - tol);
    }
    return false;
}

static void print_json(const char *path, const hf_vessel_t *v, const hf_cfgmat_t *cm,
                       const double tau_d[HF_DOF], hf_thr_mask_t failed_thr, const int32_t *groups,
                       uint32_t n_groups, const alloc_result_t *r, const hf_thrmap_output_t *tm)
{
    hf_json_t j;
    char label[64];
    hf_json_init(&j, stdout);
    hf_json_begin_object(&j);
    hf_json_key(&j, "schema");
    hf_json_str(&j, "holdfast.alloc/1");
    hf_json_key(&j, "file");
    hf_json_str(&j, path);
    hf_json_key(&j, "vessel");
    hf_json_str(&j, v->name);
    hf_json_key(&j, "method");
    hf_json_str(&j, r->method);
    hf_json_key(&j, "tau_demand");
    hf_json_num_array(&j, tau_d, HF_DOF);
    hf_json_key(&j, "failed_ids");
    hf_json_begin_array(&j);
    for (uint32_t i = 0; i < v->n_thrusters; ++i) {
        if (((failed_thr >> i) & 1U) != 0U) {
            hf_json_int(&j, v->thr[i].id);
        }
    }
    hf_json_end_array(&j);
    hf_json_key(&j, "failed_groups");
    hf_json_begin_array(&j);
    for (uint32_t g = 0; g < n_groups; ++g) {
        hf_json_int(&j, groups[g]);
    }
    hf_json_end_array(&j);
    hf_json_key(&j, "status");
    hf_json_str(&j, r->status);
    hf_json_key(&j, "flags");
    hf_json_begin_array(&j);
    for (uint32_t k = 0; k < r->n_flags; ++k) {
        hf_json_str(&j, r->flag_names[k]);
    }
    hf_json_end_array(&j);

    hf_json_key(&j, "columns");
    hf_json_begin_array(&j);
    for (uint32_t c = 0; c < cm->m; ++c) {
        hf_core_col_label(v, cm->col_thr[c], cm->col_kind[c], label, sizeof label);
        hf_json_str(&j, label);
    }
    hf_json_end_array(&j);
    double f[HF_MAX_GEN];
    for (uint32_t c = 0; c < r->m; ++c) {
        f[c] = (double)r->f[c];
    }
    hf_json_key(&j, "f_N");
    hf_json_num_array(&j, f, r->m);
    hf_json_key(&j, "tau_achieved");
    hf_json_num_array(&j, r->tau_achieved, HF_DOF);
    double err[HF_DOF];
    for (uint32_t k = 0; k < HF_DOF; ++k) {
        err[k] = r->tau_achieved[k] - tau_d[k];
    }
    hf_json_key(&j, "tau_error");
    hf_json_num_array(&j, err, HF_DOF);
    hf_json_key(&j, "cost");
    hf_json_num(&j, r->cost);

    hf_json_key(&j, "thrusters");
    hf_json_begin_array(&j);
    for (uint32_t i = 0; i < v->n_thrusters; ++i) {
        const hf_thruster_cfg_t *th = &v->thr[i];
        const hf_thr_cmd_t *c = &tm->cmd[i];
        const bool sat = at_limit(th, c);
        hf_json_begin_object(&j);
        hf_json_key(&j, "id");
        hf_json_int(&j, th->id);
        hf_json_key(&j, "name");
        hf_json_str(&j, th->name);
        hf_json_key(&j, "type");
        hf_json_str(&j, hf_thruster_type_str(th->type));
        hf_json_key(&j, "failed");
        hf_json_bool(&j, ((failed_thr >> i) & 1U) != 0U);
        hf_json_key(&j, "in_allocation");
        hf_json_bool(&j, cm->thr_ncol[i] > 0U);
        hf_json_key(&j, "thrust_N");
        hf_json_num(&j, (double)c->thrust_N);
        hf_json_key(&j, "angle_deg");
        hf_json_num(&j, (double)c->angle_rad * RAD2DEG);
        hf_json_key(&j, "body_angle_deg");
        hf_json_num(&j, (double)(th->direction_rad + c->angle_rad) * RAD2DEG);
        hf_json_key(&j, "rpm");
        hf_json_num(&j, (double)c->speed_rps * 60.0);
        hf_json_key(&j, "saturated");
        hf_json_bool(&j, sat);
        hf_json_key(&j, "angle_limited");
        hf_json_bool(&j, (c->flags & HF_TM_FLAG_ANGLE_LIM) != 0U);
        hf_json_key(&j, "reversed");
        hf_json_bool(&j, (c->flags & HF_TM_FLAG_REVERSED) != 0U);
        hf_json_end_object(&j);
    }
    hf_json_end_array(&j);
    hf_json_end_object(&j);
    (void)hf_json_finish(&j);
}

static void print_text(const hf_vessel_t *v, const double tau_d[HF_DOF], hf_thr_mask_t failed_thr,
                       const alloc_result_t *r, const hf_thrmap_output_t *tm)
{
    (void)printf("%s on %s: status %s, cost %.6g\n", r->method, v->name, r->status, r->cost);
    (void)printf("tau demand   %14.6g %14.6g %14.6g\n", tau_d[0], tau_d[1], tau_d[2]);
    (void)printf("tau achieved %14.6g %14.6g %14.6g\n", r->tau_achieved[0], r->tau_achieved[1],
                 r->tau_achieved[2]);
    (void)printf("%-4s %-24s %6s %14s %10s %10s\n", "id", "name", "state", "thrust_N", "angle_deg",
                 "rpm");
    for (uint32_t i = 0; i < v->n_thrusters; ++i) {
        const hf_thr_cmd_t *c = &tm->cmd[i];
        const bool failed = ((failed_thr >> i) & 1U) != 0U;
        (void)printf("%-4d %-24s %6s %14.6g %10.3f %10.2f\n", (int)v->thr[i].id, v->thr[i].name,
                     failed                    ? "FAILED"
                     : at_limit(&v->thr[i], c) ? "SAT"
                                               : "ok",
                     (double)c->thrust_N, (double)c->angle_rad * RAD2DEG,
                     (double)c->speed_rps * 60.0);
    }
}

int hf_core_cmd_alloc(int argc, char **argv)
{
    const char *cmd = "alloc";
    const char *path = NULL;
    const char *tau_s = NULL;
    const char *method_s = NULL;
    bool json = false;
    int32_t ids[HF_MAX_THRUSTERS];
    uint32_t n_ids = 0;
    int32_t groups[HF_MAX_THRUSTERS];
    uint32_t n_groups = 0;

    for (int i = 1; i < argc; ++i) {
        const char *val = NULL;
        int r;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            (void)fputs(k_help, stdout);
            return HF_CORE_EXIT_OK;
        } else if (strcmp(argv[i], "--json") == 0) {
            json = true;
        } else if ((r = hf_core_opt_once(cmd, argc, argv, &i, "--vessel", &path)) != 0 ||
                   (r = hf_core_opt_once(cmd, argc, argv, &i, "--tau", &tau_s)) != 0 ||
                   (r = hf_core_opt_once(cmd, argc, argv, &i, "--method", &method_s)) != 0) {
            /* a single-valued option: taken, or refused when repeated */
            if (r < 0) {
                return HF_CORE_EXIT_USAGE;
            }
        } else if ((r = hf_core_opt_value(cmd, argc, argv, &i, "--failed-group", &val)) != 0) {
            uint32_t n = 0;
            if (r < 0) {
                return HF_CORE_EXIT_USAGE;
            }
            if (!hf_core_parse_ints(val, &groups[n_groups], HF_MAX_THRUSTERS - n_groups, &n)) {
                return hf_core_usage_error(cmd, "--failed-group '%s': expected G[,G...] integers",
                                           val);
            }
            n_groups += n;
        } else if ((r = hf_core_opt_value(cmd, argc, argv, &i, "--failed", &val)) != 0) {
            uint32_t n = 0;
            if (r < 0) {
                return HF_CORE_EXIT_USAGE;
            }
            if (!hf_core_parse_ints(val, &ids[n_ids], HF_MAX_THRUSTERS - n_ids, &n)) {
                return hf_core_usage_error(cmd, "--failed '%s': expected ID[,ID...] integers", val);
            }
            n_ids += n;
        } else {
            return hf_core_usage_error(cmd, "unknown argument '%s'", argv[i]);
        }
    }
    if (path == NULL) {
        return hf_core_usage_error(cmd, "--vessel FILE is required");
    }
    if (tau_s == NULL) {
        return hf_core_usage_error(cmd, "--tau X,Y,N is required");
    }
    double tau_d[HF_DOF];
    uint32_t n_tau = 0;
    if (!hf_core_parse_reals(tau_s, tau_d, HF_DOF, &n_tau) || n_tau != HF_DOF) {
        return hf_core_usage_error(cmd, "--tau '%s': expected three finite numbers X,Y,N", tau_s);
    }
    for (uint32_t k = 0; k < HF_DOF; ++k) {
        /* The float core cannot represent |tau| > FLT_MAX: refuse rather than pass inf in. */
        if (!isfinite((double)(hf_real_t)tau_d[k])) {
            return hf_core_usage_error(cmd, "--tau '%s': %g overflows the core's real type", tau_s,
                                       tau_d[k]);
        }
    }
    int want = -1; /* -1 from the file, else hf_alloc_method_t */
    if (method_s != NULL) {
        if (strcmp(method_s, "walsh") == 0) {
            want = HF_ALLOC_WALSH;
        } else if (strcmp(method_s, "minpower") == 0) {
            want = HF_ALLOC_MINPOWER;
        } else {
            return hf_core_usage_error(cmd, "--method '%s': expected walsh or minpower", method_s);
        }
    }

    static hf_vessel_t v;
    int rc = hf_core_load_vessel(cmd, path, &v);
    if (rc != HF_CORE_EXIT_OK) {
        return rc;
    }
    hf_thr_mask_t failed = 0;
    for (uint32_t k = 0; k < n_ids; ++k) {
        const int32_t idx = hf_vessel_find_id(&v, ids[k]);
        if (idx < 0) {
            return hf_core_usage_error(cmd, "--failed: no thruster with id %d in %s", (int)ids[k],
                                       path);
        }
        failed |= (hf_thr_mask_t)1U << (uint32_t)idx;
    }
    for (uint32_t k = 0; k < n_groups; ++k) {
        const hf_thr_mask_t gm = hf_vessel_group_mask(&v, groups[k]);
        if (gm == 0U) {
            return hf_core_usage_error(cmd, "--failed-group: no thruster in power group %d in %s",
                                       (int)groups[k], path);
        }
        failed |= gm;
    }

    static hf_cfgmat_t cm;
    hf_status_t st = hf_cfgmat_build(&cm, &v);
    if (st != HF_OK) {
        (void)fprintf(stderr, "hf-core %s: %s: cannot build T: %s\n", cmd, path, hf_status_str(st));
        return HF_CORE_EXIT_BAD_FILE;
    }
    const hf_real_t tau[HF_DOF] = {(hf_real_t)tau_d[0], (hf_real_t)tau_d[1], (hf_real_t)tau_d[2]};
    static alloc_result_t res;
    memset(&res, 0, sizeof res);
    const hf_alloc_method_t method = want >= 0 ? (hf_alloc_method_t)want : v.alloc_method;
    const hf_alloc_output_t *ao = NULL;
    bool walsh_refused = false;
    st = run_alloc(&v, method, failed, tau, &res, &ao, &walsh_refused);
    if (st != HF_OK) {
        (void)fprintf(stderr, "hf-core %s: %s: %s refused this vessel: %s\n", cmd, path,
                      walsh_refused ? "Walsh allocation" : "allocation", hf_status_str(st));
        return HF_CORE_EXIT_BAD_FILE;
    }
    finish_result(&v, &cm, &res);
    const hf_thrmap_output_t *tmo = &ao->thr;

    if (json) {
        print_json(path, &v, &cm, tau_d, failed, groups, n_groups, &res, tmo);
    } else {
        print_text(&v, tau_d, failed, &res, tmo);
    }
    if (fflush(stdout) != 0) {
        (void)fprintf(stderr, "hf-core %s: write error on stdout\n", cmd);
        return HF_CORE_EXIT_BAD_FILE;
    }
    return HF_CORE_EXIT_OK;
}
