/// @file hf_core_cmds.h
/// hf-core sub-commands and the helpers they share (docs/hf-core.md).
/// Adding a command: declare `int hf_core_cmd_<name>(int argc, char **argv);` here and add one
/// line to the table in hf_core_main.c. A command gets argv[0] = its own name.
/// Exit codes: 0 success, 1 bad vessel file / the allocator refused the vessel, 2 usage error.
#ifndef HF_CORE_CMDS_H
#define HF_CORE_CMDS_H

#include <stdbool.h>
#include <stdint.h>

#include "hf_vessel.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Exit status: success.
#define HF_CORE_EXIT_OK 0
/// Exit status: the vessel file is unreadable or invalid, or the vessel cannot be used as asked.
#define HF_CORE_EXIT_BAD_FILE 1
/// Exit status: bad command line (unknown flag, missing or malformed value).
#define HF_CORE_EXIT_USAGE 2

/// `hf-core describe --vessel FILE [--json]`: T, W, limits, thrusters, power groups.
int hf_core_cmd_describe(int argc, char **argv);

/// `hf-core alloc --vessel FILE --tau X,Y,N [--failed ID,..] [--failed-group G,..]
/// [--method walsh|minpower] [--json]`: one allocation.
int hf_core_cmd_alloc(int argc, char **argv);

/// `hf-core estimate --vessel FILE [--dt S] [--meas-std ..] [--wave-std ..] < in.csv > out.csv`:
/// the EKF wave filter over measured poses (hf_core_estimate.c, columns in docs/ekf.md).
int hf_core_cmd_estimate(int argc, char **argv);

/// Print "hf-core <cmd>: <message>" and a hint to stderr; returns HF_CORE_EXIT_USAGE.
int hf_core_usage_error(const char *cmd, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/// Match option `name` ("--vessel") at argv[*i], as "--vessel VALUE" or "--vessel=VALUE".
/// Returns 1 and sets *val (advancing *i past a separate value), 0 if argv[*i] is another
/// option, -1 if the value is missing (message printed).
int hf_core_opt_value(const char *cmd, int argc, char **argv, int *i, const char *name,
                      const char **val);

/// A single-valued option: as hf_core_opt_value, storing the value in *slot; an option given a
/// second time (*slot already set) is a usage error too. Returns 1 stored, 0 no match, -1 error
/// (message printed).
int hf_core_opt_once(const char *cmd, int argc, char **argv, int *i, const char *name,
                     const char **slot);

/// Parse a comma-separated list of 1..n_max finite numbers ("1e5,-2,0"). False on any
/// malformed, empty or non-finite element, or too many elements.
bool hf_core_parse_reals(const char *s, double *out, uint32_t n_max, uint32_t *n);

/// Parse a comma-separated list of 1..n_max integers in [INT32_MIN, INT32_MAX].
bool hf_core_parse_ints(const char *s, int32_t *out, uint32_t n_max, uint32_t *n);

/// Load a vessel file; on error print "hf-core <cmd>: <loader message>" to stderr and return
/// HF_CORE_EXIT_BAD_FILE, else HF_CORE_EXIT_OK.
int hf_core_load_vessel(const char *cmd, const char *path, hf_vessel_t *out);

/// Column label "<thruster name>:<axial|fx|fy>" into buf.
void hf_core_col_label(const hf_vessel_t *v, uint32_t thr_index, uint32_t kind, char *buf,
                       uint32_t len);

#ifdef __cplusplus
}
#endif
#endif
