/// @file fuzz_check.h
/// The thruster-command invariant the fuzz harnesses check (header-only): a command is finite,
/// its thrust within the thruster's rating, its shaft speed within the speed of that rating,
/// with the sign of the thrust, and its angle within the thruster's range (0 for the thrusters
/// that do not turn). A violation prints what and where, then aborts (libFuzzer reports it as a
/// crash and saves the input). Also the shipped-vessel load of the harnesses' LLVMFuzzerInitialize.
#ifndef HF_FUZZ_CHECK_H
#define HF_FUZZ_CHECK_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "hf_vessel.h"
#include "hf_vessel_load.h"

/// Relative tolerance of the rating checks: the core's rounding (float build: a few ulp of
/// float; double: far below).
#if HF_REAL_IS_FLOAT
#define FZ_REL_TOL 1e-5
#else
#define FZ_REL_TOL 1e-9
#endif

#define FZ_FAIL(...)                                                                               \
    do {                                                                                           \
        fprintf(stderr, "fuzz invariant violated: " __VA_ARGS__);                                  \
        fputc('\n', stderr);                                                                       \
        abort();                                                                                   \
    } while (0)

/// Check one command (thrust N, shaft speed rev/s, angle rad) of thruster i against cfg.
static inline void fz_check_cmd(const char *where, unsigned i, const hf_thruster_cfg_t *cfg,
                                double thrust_N, double speed_rps, double angle_rad)
{
    if (!isfinite(thrust_N) || !isfinite(speed_rps) || !isfinite(angle_rad)) {
        FZ_FAIL("%s: thruster %u: non-finite command (thrust %g N, speed %g rev/s, angle %g rad)",
                where, i, thrust_N, speed_rps, angle_rad);
    }
    const double fwd = (double)cfg->max_fwd_N, rev = (double)cfg->max_rev_N;
    if (thrust_N > fwd * (1.0 + FZ_REL_TOL) || thrust_N < -rev * (1.0 + FZ_REL_TOL)) {
        FZ_FAIL("%s: thruster %u: thrust %.17g N outside [-%g, %g] N", where, i, thrust_N, rev,
                fwd);
    }
    const double k = (double)cfg->k_thrust_N_s2;
    const double n_max = sqrt((fwd > rev ? fwd : rev) / k);
    if (fabs(speed_rps) > n_max * (1.0 + FZ_REL_TOL)) {
        FZ_FAIL("%s: thruster %u: shaft speed %.17g rev/s above the rated %g rev/s", where, i,
                speed_rps, n_max);
    }
    if ((speed_rps > 0.0 && thrust_N < 0.0) || (speed_rps < 0.0 && thrust_N > 0.0)) {
        FZ_FAIL("%s: thruster %u: speed %g rev/s and thrust %g N of opposite sign", where, i,
                speed_rps, thrust_N);
    }
    const double atol = FZ_REL_TOL * 4.0;
    if (cfg->type == HF_THR_AZIMUTH || cfg->type == HF_THR_MAIN_RUDDER) {
        if (angle_rad < (double)cfg->angle_min_rad - atol ||
            angle_rad > (double)cfg->angle_max_rad + atol) {
            FZ_FAIL("%s: thruster %u: angle %.17g rad outside [%g, %g] rad", where, i, angle_rad,
                    (double)cfg->angle_min_rad, (double)cfg->angle_max_rad);
        }
    } else if (fabs(angle_rad) > atol) {
        FZ_FAIL("%s: thruster %u: angle %g rad on a thruster that does not turn", where, i,
                angle_rad);
    }
}

/// Load the shipped tanker (vessel[0]) and ROV (vessel[1]) from config/vessels, for a
/// harness's LLVMFuzzerInitialize: once per process, never per input. Aborts with the loader's
/// message if one does not load (the harness cannot run without them).
static inline void fz_load_shipped_vessels(const char *harness, hf_vessel_t vessel[2])
{
    static const char *const files[2] = {HF_SOURCE_DIR "/config/vessels/shuttle_tanker.toml",
                                         HF_SOURCE_DIR "/config/vessels/rov_ukwial.toml"};
    for (int k = 0; k < 2; ++k) {
        char err[512];
        if (hf_vessel_load(files[k], &vessel[k], err, sizeof(err)) != HF_PORT_OK) {
            fprintf(stderr, "%s: %s\n", harness, err);
            abort();
        }
    }
}

#endif
