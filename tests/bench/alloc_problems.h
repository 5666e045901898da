/// @file alloc_problems.h
/// The allocation benchmark problems, shared by bench_baselines.c and bench_alloc.c so that the
/// allocators and their baselines are timed on identical data. Header-only (static functions),
/// compiled into each bench program with that program's hf_real_t.
///
///  - ROV X layout ([ROV-Walsh], "Ukwial"): thrusters at (0.5, 0.25), (0.5, -0.25), (-0.5, -0.25),
///    (-0.5, 0.25) m pushing along +45, -45, -135, +135 deg, 750 N each way; 64 pseudo-random
///    demands tau (X, Y within +-1000 N, N within +-150 N m). "Failed" = thruster index 2 (the
///    paper's thruster 3).
///  - Shuttle tanker ([DP-tanker]; values of config/vessels/shuttle_tanker.toml): No.1 tunnel
///    x=122 m, No.2 tunnel x=116 m (300 kN), No.3 azimuth x=108 m (350 kN), No.4 azimuth
///    x=-118 m (350 kN), No.5 tunnel x=-126 m (250 kN), No.6 main propeller with rudder x=-135 m
///    (1500 kN, rudder +-35 deg). Three classes of 16 demands each, drawn from a fixed
///    pseudo-random sequence (X in 0.2..2 MN, Y within +-0.9 MN, N within +-90 MN m) and
///    classified INDEPENDENTLY of the allocator under test (by the GSL weighted
///    pseudo-inverse, W = diag(1 / max_fwd^2) as in hf_minpower.h, and by SLSQP):
///      free      the unconstrained minimum-power solution meets every limit with margin;
///      rudder    it needs more than 38 deg of rudder, all magnitudes stay below 90 % of their
///                limits, and the SLSQP optimum is feasible with no magnitude limit active;
///      saturated it exceeds a thrust magnitude limit by more than 5 % (main propeller still
///                pushing ahead), and the SLSQP optimum is feasible (residual < 1e-9).
#ifndef HF_BENCH_ALLOC_PROBLEMS_H
#define HF_BENCH_ALLOC_PROBLEMS_H

#include <math.h>
#include <string.h>

#include "baselines.h"
#include "hf_geometry.h"
#if HF_BENCH_HAVE_PORT
#include <stdio.h>

#include "hf_vessel_load.h"
#endif
#include "hf_math.h"
#include "hf_vessel.h"

/// Number of demands in each ROV table (a power of two, see hf_bench.h).
#define HF_BP_ROV_NTAU 64
/// Number of demands in each tanker class.
#define HF_BP_TANKER_NTAU 16
/// The ROV's failed thruster in the "failed" cases.
#define HF_BP_ROV_FAILED 2u

#define HF_BP_DEG (3.14159265358979323846 / 180.0)

/// Deterministic pseudo-random numbers (64-bit LCG, Knuth's MMIX constants), uniform in [lo, hi).
static inline double hf_bp_uniform(uint64_t *state, double lo, double hi)
{
    *state = *state * 6364136223846793005ull + 1442695040888963407ull;
    const double u = (double)(*state >> 11) * (1.0 / 9007199254740992.0);
    return lo + (hi - lo) * u;
}

// ---- ROV ---------------------------------------------------------------------------------------

typedef struct {
    double t[3][4];                     ///< T, double
    double tau[HF_BP_ROV_NTAU][3];      ///< demands, double
    hf_real_t tau_r[HF_BP_ROV_NTAU][3]; ///< the same in hf_real_t
    double max_N;                       ///< limit each way, N
} hf_bp_rov_t;

static inline void hf_bp_rov_init(hf_bp_rov_t *p)
{
    static const double pos[4][2] = {{0.5, 0.25}, {0.5, -0.25}, {-0.5, -0.25}, {-0.5, 0.25}};
    static const double ang_deg[4] = {45.0, -45.0, -135.0, 135.0};
    for (int i = 0; i < 4; ++i) {
        const double a = ang_deg[i] * HF_BP_DEG;
        p->t[0][i] = cos(a);
        p->t[1][i] = sin(a);
        p->t[2][i] = pos[i][0] * sin(a) - pos[i][1] * cos(a);
    }
    p->max_N = 750.0;
    uint64_t st = 0x5eed0001u;
    for (int k = 0; k < HF_BP_ROV_NTAU; ++k) {
        p->tau[k][0] = hf_bp_uniform(&st, -1000.0, 1000.0);
        p->tau[k][1] = hf_bp_uniform(&st, -1000.0, 1000.0);
        p->tau[k][2] = hf_bp_uniform(&st, -150.0, 150.0);
        for (int r = 0; r < 3; ++r) {
            p->tau_r[k][r] = (hf_real_t)p->tau[k][r];
        }
    }
}

/// Dense 4x3 pseudo-inverse P of the ROV's T (f = P tau) with thruster `failed` removed
/// (failed >= 4: none), by the GSL SVD baseline. Returns 0 or -1.
static inline int hf_bp_rov_pinv(const hf_bp_rov_t *p, uint32_t failed, double pinv[4][3])
{
    double s[4] = {1.0, 1.0, 1.0, 1.0};
    if (failed < 4) {
        s[failed] = 0.0;
    }
    hf_bl_wpinv_t w;
    if (hf_bl_wpinv_init(&w, 4, &p->t[0][0], s) != 0) {
        return -1;
    }
    const int rc = hf_bl_wpinv_matrix(&w, &pinv[0][0]);
    hf_bl_wpinv_free(&w);
    return rc == 0 ? 0 : -1;
}

// ---- tanker ------------------------------------------------------------------------------------

typedef enum {
    HF_BP_FREE = 0,
    HF_BP_RUDDER = 1,
    HF_BP_SATURATED = 2,
    HF_BP_NCLASS = 3
} hf_bp_class_t;

typedef struct {
    hf_vessel_t vessel;
    hf_cfgmat_t cm;
    size_t m;                    ///< columns of T
    double t[3][HF_BL_MAX_COLS]; ///< T (double, row stride HF_BL_MAX_COLS)
    double fmax[HF_BL_MAX_COLS]; ///< max_fwd_N of each column's thruster
    hf_bl_wpinv_t gsl;           ///< weighted pinv, W = diag(1 / fmax^2)
    hf_bl_slsqp_t slsqp;         ///< full constrained problem
    double tau[HF_BP_NCLASS][HF_BP_TANKER_NTAU][3];
    hf_real_t tau_r[HF_BP_NCLASS][HF_BP_TANKER_NTAU][3];
    double slsqp_cost[HF_BP_NCLASS][HF_BP_TANKER_NTAU]; ///< SLSQP optimum (NAN for free)
    uint32_t candidates;                                ///< demands drawn to fill the classes
    int ready;
} hf_bp_tanker_t;

static inline void hf_bp_thr(hf_thruster_cfg_t *t, int32_t id, hf_thruster_type_t type,
                             const char *name, double x, double fwd, double rev, double amin_deg,
                             double amax_deg)
{
    memset(t, 0, sizeof *t);
    t->id = id;
    t->type = type;
    strncpy(t->name, name, sizeof t->name - 1);
    t->x_m = (hf_real_t)x;
    t->direction_rad = (hf_real_t)(type == HF_THR_TUNNEL ? 90.0 * HF_BP_DEG : 0.0);
    t->max_fwd_N = (hf_real_t)fwd;
    t->max_rev_N = (hf_real_t)rev;
    t->k_thrust_N_s2 = (hf_real_t)(fwd / 400.0); // placeholder, not read by the allocators
    t->angle_min_rad = (hf_real_t)(amin_deg * HF_BP_DEG);
    t->angle_max_rad = (hf_real_t)(amax_deg * HF_BP_DEG);
    t->angle_rate_rad_s = (hf_real_t)(9.0 * HF_BP_DEG);
    t->speed_rate_rps_s = HF_R(0.25);
    t->time_const_s = HF_R(3.0);
    t->power_group = id;
}

/// The tanker's thrusters as in config/vessels/shuttle_tanker.toml (the allocation-relevant
/// fields; k, rates and time constants are placeholders the allocators do not read). Programs
/// linked with hf_port (HF_BENCH_HAVE_PORT, the double variants) load the file itself and
/// refuse to run if this copy differs from it, so the float variants, which cannot link the
/// double-core port library, use data that the same run has verified.
static inline void hf_bp_tanker_vessel(hf_vessel_t *v)
{
    memset(v, 0, sizeof *v);
    strncpy(v->name, "shuttle_tanker", sizeof v->name - 1);
    v->n_thrusters = 6;
    v->alloc_method = HF_ALLOC_MINPOWER;
    hf_bp_thr(&v->thr[0], 1, HF_THR_TUNNEL, "No.1 bow tunnel", 122.0, 300e3, 300e3, 0, 0);
    hf_bp_thr(&v->thr[1], 2, HF_THR_TUNNEL, "No.2 bow tunnel", 116.0, 300e3, 300e3, 0, 0);
    hf_bp_thr(&v->thr[2], 3, HF_THR_AZIMUTH, "No.3 bow azimuth", 108.0, 350e3, 0.0, -180, 180);
    hf_bp_thr(&v->thr[3], 4, HF_THR_AZIMUTH, "No.4 aft azimuth", -118.0, 350e3, 210e3, -180, 180);
    hf_bp_thr(&v->thr[4], 5, HF_THR_TUNNEL, "No.5 aft tunnel", -126.0, 250e3, 250e3, 0, 0);
    hf_bp_thr(&v->thr[5], 6, HF_THR_MAIN_RUDDER, "No.6 main prop+rudder", -135.0, 1500e3, 900e3,
              -35, 35);
}

/// How far a generalised thrust vector is from the limits: the largest utilisation
/// |f| / limit over the thrusters (tunnel by sign, azimuth and main by magnitude), and the main
/// propeller's rudder angle (deg, from atan2(fy, fx); 180 when it pushes astern).
static inline void hf_bp_tanker_usage(const hf_bp_tanker_t *p, const double *f, double *util,
                                      double *rudder_deg)
{
    *util = 0.0;
    *rudder_deg = 0.0;
    for (uint32_t i = 0; i < p->vessel.n_thrusters; ++i) {
        const hf_thruster_cfg_t *t = &p->vessel.thr[i];
        const uint32_t c = p->cm.thr_col[i];
        double u;
        if (p->cm.thr_ncol[i] == 1) {
            u = f[c] >= 0.0 ? f[c] / (double)t->max_fwd_N
                            : (t->max_rev_N > 0 ? -f[c] / (double)t->max_rev_N : (double)INFINITY);
        } else {
            u = hypot(f[c], f[c + 1]) / (double)t->max_fwd_N;
            if (t->type == HF_THR_MAIN_RUDDER) {
                *rudder_deg = f[c] > 0.0 ? fabs(atan2(f[c + 1], f[c])) / HF_BP_DEG : 180.0;
            }
        }
        *util = fmax(*util, u);
    }
}

/// Set up T, the GSL and SLSQP baselines and the three demand classes. Idempotent (the first
/// call does the work). Returns 0, or -1 when a baseline cannot be created or a class cannot be
/// filled from 50000 candidates.
static inline int hf_bp_tanker_init(hf_bp_tanker_t *p)
{
    if (p->ready) {
        return 0;
    }
    hf_bp_tanker_vessel(&p->vessel);
#if HF_BENCH_HAVE_PORT
    {
        static hf_vessel_t file; // static: hf_vessel_t is a few kB
        char err[256] = "";
        const char *path = HF_SOURCE_DIR "/config/vessels/shuttle_tanker.toml";
        if (hf_vessel_load(path, &file, err, sizeof err) != HF_PORT_OK) {
            fprintf(stderr, "alloc_problems: %s\n", err);
            return -1;
        }
        int same = file.n_thrusters == p->vessel.n_thrusters;
        for (uint32_t i = 0; same && i < file.n_thrusters; ++i) {
            const hf_thruster_cfg_t *a = &file.thr[i], *b = &p->vessel.thr[i];
            const bool rot = a->type == HF_THR_AZIMUTH || a->type == HF_THR_MAIN_RUDDER;
            same = a->type == b->type && a->x_m == b->x_m && a->y_m == b->y_m &&
                   fabs(a->direction_rad - b->direction_rad) < 1e-12 &&
                   a->max_fwd_N == b->max_fwd_N && a->max_rev_N == b->max_rev_N &&
                   (!rot || (fabs(a->angle_min_rad - b->angle_min_rad) < 1e-12 &&
                             fabs(a->angle_max_rad - b->angle_max_rad) < 1e-12));
        }
        if (!same) {
            fprintf(stderr, "alloc_problems: the built-in tanker differs from %s\n", path);
            return -1;
        }
        p->vessel = file;
    }
#endif
    if (hf_cfgmat_build(&p->cm, &p->vessel) != HF_OK) {
        return -1;
    }
    p->m = p->cm.m;
    double tflat[3 * HF_BL_MAX_COLS], s[HF_BL_MAX_COLS];
    for (size_t j = 0; j < p->m; ++j) {
        p->fmax[j] = (double)p->vessel.thr[p->cm.col_thr[j]].max_fwd_N;
        s[j] = p->fmax[j]; // W^(-1/2) with W = 1 / fmax^2 (hf_minpower.h)
        for (size_t r = 0; r < 3; ++r) {
            p->t[r][j] = (double)p->cm.t[r][j];
            tflat[r * p->m + j] = p->t[r][j];
        }
    }
    if (hf_bl_wpinv_init(&p->gsl, p->m, tflat, s) != 0) {
        return -1;
    }

    // SLSQP: forward main propeller only (the demands all have surge > 0 and the classes keep the
    // main propeller pushing ahead), so the feasible set is convex and SLSQP finds the optimum.
    hf_bl_slsqp_t *q = &p->slsqp;
    memset(q, 0, sizeof *q);
    q->m = p->m;
    q->tau_scale[0] = 1e6;
    q->tau_scale[1] = 1e6;
    q->tau_scale[2] = 1e8;
    for (size_t j = 0; j < p->m; ++j) {
        for (size_t r = 0; r < 3; ++r) {
            q->t[r][j] = p->t[r][j];
        }
        q->w[j] = 1.0 / (p->fmax[j] * p->fmax[j]);
        q->scale[j] = p->fmax[j];
    }
    for (uint32_t i = 0; i < p->vessel.n_thrusters; ++i) {
        const hf_thruster_cfg_t *t = &p->vessel.thr[i];
        const size_t c = p->cm.thr_col[i];
        const double fwd = (double)t->max_fwd_N;
        if (p->cm.thr_ncol[i] == 1) {
            q->lo[c] = -(double)t->max_rev_N;
            q->hi[c] = fwd;
            continue;
        }
        q->lo[c] = -fwd;
        q->hi[c] = fwd;
        q->lo[c + 1] = -fwd;
        q->hi[c + 1] = fwd;
        q->circle_a[q->n_circle] = c;
        q->circle_b[q->n_circle] = c + 1;
        q->circle_r[q->n_circle] = fwd;
        q->n_circle++;
        if (t->type == HF_THR_MAIN_RUDDER) {
            q->lo[c] = 0.0;
            q->cone_x[q->n_cone] = c;
            q->cone_y[q->n_cone] = c + 1;
            q->cone_tan[q->n_cone] = tan((double)t->angle_max_rad);
            q->n_cone++;
        }
    }
    q->ftol_rel = 1e-12;
    if (hf_bl_slsqp_init(q) != 0) {
        return -1;
    }

    uint32_t have[HF_BP_NCLASS] = {0, 0, 0};
    uint64_t st = 0x5eed0002u;
    double f[HF_BL_MAX_COLS], fs[HF_BL_MAX_COLS];
    for (p->candidates = 0; p->candidates < 50000; ++p->candidates) {
        if (have[0] == HF_BP_TANKER_NTAU && have[1] == HF_BP_TANKER_NTAU &&
            have[2] == HF_BP_TANKER_NTAU) {
            break;
        }
        const double tau[3] = {hf_bp_uniform(&st, 2e5, 2.0e6), hf_bp_uniform(&st, -9e5, 9e5),
                               hf_bp_uniform(&st, -9e7, 9e7)};
        if (hf_bl_wpinv_solve(&p->gsl, tau, f) != 0) {
            return -1;
        }
        double util, rud;
        hf_bp_tanker_usage(p, f, &util, &rud);
        hf_bp_class_t cls;
        if (util < 0.95 && rud < 33.0) {
            cls = HF_BP_FREE;
        } else if (util < 0.9 && rud > 38.0 && rud < 90.0) {
            cls = HF_BP_RUDDER;
        } else if (util > 1.05 && rud < 90.0) {
            cls = HF_BP_SATURATED;
        } else {
            continue;
        }
        if (have[cls] == HF_BP_TANKER_NTAU) {
            continue;
        }
        double cost = NAN;
        if (cls != HF_BP_FREE) {
            cost = hf_bl_slsqp_solve(q, tau, fs);
            if (!isfinite(cost) || hf_bl_slsqp_residual(q, tau, fs) > 1e-9) {
                continue;
            }
            double u2, r2;
            hf_bp_tanker_usage(p, fs, &u2, &r2);
            if (cls == HF_BP_RUDDER && u2 > 0.98) {
                continue;
            }
        }
        for (int r = 0; r < 3; ++r) {
            p->tau[cls][have[cls]][r] = tau[r];
            p->tau_r[cls][have[cls]][r] = (hf_real_t)tau[r];
        }
        p->slsqp_cost[cls][have[cls]] = cost;
        have[cls]++;
    }
    if (have[0] < HF_BP_TANKER_NTAU || have[1] < HF_BP_TANKER_NTAU || have[2] < HF_BP_TANKER_NTAU) {
        return -1;
    }
    p->ready = 1;
    return 0;
}

#endif
