/// @file hf_vessel_load.h
/// Vessel-file loader: config/vessels/*.toml (docs/vessel-file.md) -> hf_vessel_t.
///
/// Converts the file's edge units to SI: *_deg -> rad, *_deg_s -> rad/s, *_deg_s2 -> rad/s^2,
/// speed_rate_rpm_s -> rev/s^2. Validates every field and refuses the file, with one message
/// "file:line: field: problem" (e.g. "shuttle.toml:57: thruster[2].max_thrust_fwd_N: must be
/// finite (got nan)"), on the first of: a syntax error, a missing required field, a value of the
/// wrong type, NaN/inf, a value outside its range (negative thrust, non-positive coefficient,
/// angle_min > angle_max, ...), an unknown thruster type or allocation method, a duplicate
/// thruster id, too many thrusters (> HF_MAX_THRUSTERS), an unknown table or key (typos do not
/// pass silently), and a horizontal layout that cannot act in surge, sway and yaw
/// (hf_cfgmat_rank over all columns < 3).
/// Thrusters are numbered in messages by their 0-based position in the file, which is also
/// their index in hf_vessel_t.thr: thruster[0] is the first [[thruster]] block.
/// Tables [plant] and [plant.*] (and arrays [[plant.*]]) belong to the plant simulator and are
/// skipped without checks.
#ifndef HF_VESSEL_LOAD_H
#define HF_VESSEL_LOAD_H

#include <stddef.h>

#include "hf_toml.h"
#include "hf_vessel.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Extra particulars of [vessel] that hf_vessel_t does not carry (the plant uses them).
/// A field absent from the file is 0.
typedef struct {
    double beam_m;          ///< beam, m
    double draft_m;         ///< draft, m
    double displacement_m3; ///< displacement volume, m^3
    double block_coeff;     ///< block coefficient Cb, (0, 1]
} hf_vessel_extra_t;

/// Load and validate the vessel file at path into *out (fully overwritten on success; on error
/// its contents are unspecified). extra may be NULL. err receives the message (NUL-terminated,
/// truncated to err_len). Returns:
///  HF_OK; HF_E_ARG for NULL arguments or a file that cannot be read; HF_E_CONFIG for syntax
///  errors, missing/unknown/mistyped fields, unknown types, duplicate ids; HF_E_RANGE for
///  NaN/inf and out-of-range values; HF_E_CAPACITY for too many thrusters or columns;
///  HF_E_UNDERACTUATED when the horizontal layout has rank < 3.
/// Uses one heap-allocated parse document (about 100 KB), freed before returning.
hf_status_t hf_vessel_load(const char *path, hf_vessel_t *out, hf_vessel_extra_t *extra, char *err,
                           size_t err_len);

/// As hf_vessel_load, from an already parsed document (the plant parses the file once and reads
/// its own [plant.*] tables from the same document). Messages use doc->source as the file name.
hf_status_t hf_vessel_from_toml(const hf_toml_doc_t *doc, hf_vessel_t *out,
                                hf_vessel_extra_t *extra, char *err, size_t err_len);

/// Name of an allocation method as written in vessel files: "auto", "walsh", "minpower";
/// "?" for an unknown value.
const char *hf_alloc_method_str(hf_alloc_method_t m);

#ifdef __cplusplus
}
#endif
#endif
