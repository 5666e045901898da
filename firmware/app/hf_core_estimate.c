/// @file hf_core_estimate.c
/// `hf-core estimate`: run the EKF wave filter (hf_ekf.h) over a CSV of measurements, so that
/// external scripts can check the filter. Columns: docs/ekf.md ("hf-core estimate").
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hf_core_cmds.h"
#include "hf_ekf.h"
#include "hf_math.h"

#define DEG2RAD (3.14159265358979323846 / 180.0)
#define RAD2DEG (180.0 / 3.14159265358979323846)

static const char *const k_help =
    "usage: hf-core estimate --vessel FILE [--dt S] [--meas-std SX,SY,SPSI_DEG]\n"
    "                        [--wave-std WX,WY,WPSI_DEG] < measurements.csv > estimates.csv\n"
    "  EKF wave filter (LF pose, body velocity, bias, WF motion) on measured poses.\n"
    "  Input rows: time_s,x_m,y_m,psi_deg[,tau_x_N,tau_y_N,tau_n_Nm]  (earth frame; psi in\n"
    "  degrees; tau = body-frame thrust acting since the previous row, 0 if absent). An empty\n"
    "  or 'nan' x, y or psi means no measurement in that row (prediction only). Lines starting\n"
    "  with '#' and a first line starting with 'time' are skipped. Rows must be dt apart (dt:\n"
    "  --dt, or the first two rows' spacing); a gap of k dt is filled with k-1 predictions.\n"
    "  Output rows: time_s,x_m,y_m,psi_deg,u_m_s,v_m_s,r_deg_s,bias_x_N,bias_y_N,bias_n_Nm,\n"
    "  wf_x_m,wf_y_m,wf_psi_deg,std_x_m,std_y_m,std_psi_deg,meas   (LF estimate after the\n"
    "  row's measurement; bias in the earth frame; meas = init|fused|missing|nan|gated|reinit).\n"
    "  Tuning: the vessel file's mass, damping, wave period and damping (docs/ekf.md); the\n"
    "  options override the noise levels. Exit 0 ok, 1 bad vessel file, 2 usage or bad input.\n";

/// One parsed input row.
typedef struct {
    double t;
    double z[3];
    bool z_ok;
    double tau[3];
} row_t;

static bool is_blank(const char *s)
{
    while (*s == ' ' || *s == '\t' || *s == '\r' || *s == '\n') {
        ++s;
    }
    return *s == '\0';
}

/// Parse "t,x,y,psi[,X,Y,N]". Returns 1 on a row, 0 on a line to skip, -1 on an error.
static int parse_row(char *line, row_t *r)
{
    if (line[0] == '#' || is_blank(line) || strncmp(line, "time", 4) == 0) {
        return 0;
    }
    double v[7] = {0, 0, 0, 0, 0, 0, 0};
    bool have[7] = {false, false, false, false, false, false, false};
    char *p = line;
    int n = 0;
    for (;;) {
        char *end = p;
        while (*end != ',' && *end != '\0' && *end != '\n' && *end != '\r') {
            ++end;
        }
        const char sep = *end;
        *end = '\0';
        if (n >= 7) {
            return -1;
        }
        if (!is_blank(p)) {
            char *q = NULL;
            v[n] = strtod(p, &q);
            if (q == p || !is_blank(q)) {
                return -1;
            }
            have[n] = isfinite(v[n]) != 0;
            if (!have[n] && n != 1 && n != 2 && n != 3) {
                return -1; /* time and tau must be finite */
            }
        }
        ++n;
        if (sep != ',') {
            break;
        }
        p = end + 1;
    }
    if (n != 4 && n != 7) {
        return -1;
    }
    if (!have[0]) {
        return -1;
    }
    if (n == 7 && (!have[4] || !have[5] || !have[6])) {
        return -1;
    }
    r->t = v[0];
    r->z_ok = have[1] && have[2] && have[3];
    r->z[0] = v[1];
    r->z[1] = v[2];
    r->z[2] = v[3] * DEG2RAD;
    for (int j = 0; j < 3; ++j) {
        r->tau[j] = n == 7 ? v[4 + j] : 0.0;
    }
    return 1;
}

static const char *meas_name(hf_ekf_meas_t m)
{
    switch (m) {
    case HF_EKF_MEAS_FUSED:
        return "fused";
    case HF_EKF_MEAS_MISSING:
        return "missing";
    case HF_EKF_MEAS_NAN:
        return "nan";
    case HF_EKF_MEAS_GATED:
        return "gated";
    case HF_EKF_MEAS_REINIT:
        return "reinit";
    case HF_EKF_MEAS_INIT:
        return "init";
    }
    return "?";
}

static void print_row(double t, const hf_ekf_output_t *o)
{
    (void)printf("%.6f,%.6f,%.6f,%.6f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,"
                 "%s\n",
                 t, (double)o->eta[0], (double)o->eta[1], (double)o->eta[2] * RAD2DEG,
                 (double)o->nu[0], (double)o->nu[1], (double)o->nu[2] * RAD2DEG, (double)o->bias[0],
                 (double)o->bias[1], (double)o->bias[2], (double)o->eta_wf[0], (double)o->eta_wf[1],
                 (double)o->eta_wf[2] * RAD2DEG, (double)o->eta_std[0], (double)o->eta_std[1],
                 (double)o->eta_std[2] * RAD2DEG, meas_name(o->meas));
}

/// A triple of positive finite numbers, the third in degrees (converted to rad).
static bool parse_std3(const char *s, hf_real_t out[3])
{
    double v[3];
    uint32_t n = 0;
    if (!hf_core_parse_reals(s, v, 3, &n) || n != 3) {
        return false;
    }
    for (int j = 0; j < 3; ++j) {
        if (!(v[j] > 0.0)) {
            return false;
        }
        out[j] = (hf_real_t)(j == 2 ? v[j] * DEG2RAD : v[j]);
    }
    return true;
}

/// The filter and its configuration live in static storage (about 4 kB).
static hf_ekf_t g_ekf;
static hf_vessel_t g_vessel;

static void step(const row_t *r, bool with_z, hf_ekf_output_t *o)
{
    hf_ekf_input_t in;
    for (int j = 0; j < 3; ++j) {
        in.z[j] = (hf_real_t)r->z[j];
        in.tau_prev[j] = (hf_real_t)r->tau[j];
    }
    in.z_valid = with_z && r->z_ok;
    hf_ekf_step(&g_ekf, &in, o);
}

int hf_core_cmd_estimate(int argc, char **argv)
{
    const char *cmd = "estimate";
    const char *path = NULL;
    const char *dt_s = NULL;
    const char *meas_s = NULL;
    const char *wave_s = NULL;
    for (int i = 1; i < argc; ++i) {
        int r;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            (void)fputs(k_help, stdout);
            return HF_CORE_EXIT_OK;
        } else if ((r = hf_core_opt_once(cmd, argc, argv, &i, "--vessel", &path)) != 0 ||
                   (r = hf_core_opt_once(cmd, argc, argv, &i, "--dt", &dt_s)) != 0 ||
                   (r = hf_core_opt_once(cmd, argc, argv, &i, "--meas-std", &meas_s)) != 0 ||
                   (r = hf_core_opt_once(cmd, argc, argv, &i, "--wave-std", &wave_s)) != 0) {
            /* a single-valued option: taken, or refused when repeated */
            if (r < 0) {
                return HF_CORE_EXIT_USAGE;
            }
        } else {
            return hf_core_usage_error(cmd, "unknown option '%s'", argv[i]);
        }
    }
    if (path == NULL) {
        return hf_core_usage_error(cmd, "--vessel FILE is required");
    }
    double dt = 0.0;
    if (dt_s != NULL) {
        uint32_t n = 0;
        if (!hf_core_parse_reals(dt_s, &dt, 1, &n) || n != 1 || !(dt > 0.0)) {
            return hf_core_usage_error(cmd, "--dt '%s': expected a positive number of seconds",
                                       dt_s);
        }
    }
    hf_real_t meas_std[3] = {HF_R(0.0), HF_R(0.0), HF_R(0.0)};
    hf_real_t wave_std[3] = {HF_R(0.0), HF_R(0.0), HF_R(0.0)};
    if (meas_s != NULL && !parse_std3(meas_s, meas_std)) {
        return hf_core_usage_error(cmd, "--meas-std '%s': expected SX,SY,SPSI_DEG > 0", meas_s);
    }
    if (wave_s != NULL && !parse_std3(wave_s, wave_std)) {
        return hf_core_usage_error(cmd, "--wave-std '%s': expected WX,WY,WPSI_DEG > 0", wave_s);
    }
    const int rc = hf_core_load_vessel(cmd, path, &g_vessel);
    if (rc != HF_CORE_EXIT_OK) {
        return rc;
    }

    char line[512];
    row_t rows[2];
    int n_rows = 0;
    long lineno = 0;
    bool started = false;
    double t_prev = 0.0;
    (void)printf("time_s,x_m,y_m,psi_deg,u_m_s,v_m_s,r_deg_s,bias_x_N,bias_y_N,bias_n_Nm,"
                 "wf_x_m,wf_y_m,wf_psi_deg,std_x_m,std_y_m,std_psi_deg,meas\n");
    /* The first row (or two, to infer dt) is buffered until the filter is configured. */
    for (;;) {
        const bool eof = fgets(line, sizeof line, stdin) == NULL;
        row_t r;
        memset(&r, 0, sizeof r);
        if (!eof) {
            ++lineno;
            if (strchr(line, '\n') == NULL && !feof(stdin)) {
                (void)fprintf(stderr, "hf-core estimate: line %ld: longer than %zu bytes\n", lineno,
                              sizeof line - 1U);
                return HF_CORE_EXIT_USAGE;
            }
            const int pr = parse_row(line, &r);
            if (pr < 0) {
                (void)fprintf(stderr,
                              "hf-core estimate: line %ld: expected time_s,x_m,y_m,psi_deg"
                              "[,tau_x_N,tau_y_N,tau_n_Nm] (finite time and tau)\n",
                              lineno);
                return HF_CORE_EXIT_USAGE;
            }
            if (pr == 0) {
                continue;
            }
        }
        if (!started) {
            if (!eof) {
                rows[n_rows++] = r;
            }
            if (!eof && dt <= 0.0 && n_rows < 2) {
                continue;
            }
            if (n_rows == 0) {
                return HF_CORE_EXIT_OK; /* no data */
            }
            if (dt <= 0.0) {
                if (n_rows < 2 || !(rows[1].t > rows[0].t)) {
                    (void)fprintf(stderr, "hf-core estimate: cannot infer dt from the first "
                                          "rows; give --dt\n");
                    return HF_CORE_EXIT_USAGE;
                }
                dt = rows[1].t - rows[0].t;
            }
            hf_ekf_config_t cfg;
            (void)hf_ekf_config_default(&cfg, &g_vessel, (hf_real_t)dt);
            for (int j = 0; j < 3; ++j) {
                if (meas_s != NULL) {
                    cfg.meas_std[j] = meas_std[j];
                }
                if (wave_s != NULL) {
                    cfg.wave_std[j] = wave_std[j];
                }
            }
            const hf_status_t st = hf_ekf_init(&g_ekf, &cfg);
            if (st != HF_OK) {
                (void)fprintf(stderr,
                              "hf-core estimate: %s: the estimator refuses this vessel (%s): "
                              "mass_diag > 0, damp_lin >= 0, wave_peak_period_s > 0 and "
                              "0 < wave_damping < 1 are needed\n",
                              path, hf_status_str(st));
                return HF_CORE_EXIT_BAD_FILE;
            }
            started = true;
            for (int k = 0; k < n_rows; ++k) {
                hf_ekf_output_t o;
                if (k > 0) {
                    const double gap = (rows[k].t - t_prev) / dt;
                    if (!(gap > 0.5)) {
                        (void)fprintf(stderr, "hf-core estimate: time does not increase\n");
                        return HF_CORE_EXIT_USAGE;
                    }
                }
                step(&rows[k], true, &o);
                print_row(rows[k].t, &o);
                t_prev = rows[k].t;
            }
            if (eof) {
                break;
            }
            continue;
        }
        if (eof) {
            break;
        }
        const double gap = (r.t - t_prev) / dt;
        if (!(gap > 0.5) || gap > 1e7) {
            (void)fprintf(stderr,
                          "hf-core estimate: line %ld: time %.6f does not follow %.6f by about "
                          "dt = %g s\n",
                          lineno, r.t, t_prev, dt);
            return HF_CORE_EXIT_USAGE;
        }
        /* A gap of k dt: k - 1 prediction-only ticks with the row's thrust, then the row. */
        const long k = lround(gap);
        for (long g = 1; g < k; ++g) {
            hf_ekf_output_t o;
            step(&r, false, &o);
        }
        hf_ekf_output_t o;
        step(&r, true, &o);
        print_row(r.t, &o);
        t_prev = r.t;
    }
    return HF_CORE_EXIT_OK;
}
