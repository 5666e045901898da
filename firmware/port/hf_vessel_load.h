/// @file hf_vessel_load.h
/// Vessel-file loader: config/vessels/*.toml (docs/vessel-file.md) -> hf_vessel_t.
///
/// Converts the file's edge units to SI: *_deg -> rad, *_deg_s -> rad/s, *_deg_s2 -> rad/s^2,
/// speed_rate_rpm_s -> rev/s^2. Validates every field it reads and refuses the file, with one
/// message "file:line: field: problem" (e.g. "shuttle.toml:57: thruster[2].max_thrust_fwd_N:
/// must be finite (got nan)"), on the first of: a syntax error, a missing required field, a value
/// of the wrong type, NaN/inf, a value outside its range (negative thrust, non-positive
/// coefficient, angle_min > angle_max, ...), an unknown thruster type or allocation method, a
/// duplicate thruster id, too many thrusters (> HF_MAX_THRUSTERS), an unknown table or key (typos
/// do not pass silently), and a horizontal layout that cannot act in surge, sway and yaw
/// (hf_cfgmat_rank over all columns < 3).
/// Thrusters are numbered in messages by their 0-based position in the file, which is also
/// their index in hf_vessel_t.thr: thruster[0] is the first [[thruster]] block.
///
/// Plant-only data is the plant simulator's: tables [plant] and [plant.*] (and arrays
/// [[plant.*]]) are skipped, and the plant-only keys of the controller's tables (the hull
/// particulars beam_m, draft_m, displacement_m3, block_coeff in [vessel]) are accepted by name
/// but not read or checked here. Every other key of [vessel], [control], [guidance], [estimator],
/// [depth] and [[thruster]] must be one the loader knows.
#ifndef HF_VESSEL_LOAD_H
#define HF_VESSEL_LOAD_H

#include <stddef.h>

#include "hf_port_status.h"
#include "hf_toml.h"
#include "hf_vessel.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Load and validate the vessel file at path into *out (fully overwritten on success; on error
/// its contents are unspecified). err receives the message (NUL-terminated, truncated to
/// err_len; may be NULL with err_len 0). Returns (hf_port_status.h):
///  - HF_PORT_OK;
///  - HF_PORT_E_IO: the file cannot be opened or read; HF_PORT_E_NOMEM: no memory for the parse
///    document or the file buffer; HF_PORT_E_SYNTAX: not in the TOML subset of hf_toml.h;
///  - HF_PORT_E_MISSING: a required table or key is absent;
///  - HF_PORT_E_TYPE: a value of the wrong type or shape (a string for a number, a float id, an
///    array of the wrong length);
///  - HF_PORT_E_RANGE: NaN, inf or a value outside its range (also a name that is too long);
///  - HF_PORT_E_CONFIG: an unknown table or key, thruster type or allocation method, a duplicate
///    id, a key on a thruster type it does not apply to, a depth loop without a vertical
///    thruster;
///  - HF_PORT_E_CAPACITY: too many thrusters, a file beyond a parser capacity;
///  - HF_PORT_E_UNDERACTUATED: the horizontal layout has rank < 3;
///  - HF_PORT_E_ARG: path or out is NULL (a programming error, not a property of the file).
/// Uses one heap-allocated parse document (about 100 KB), freed before returning.
hf_port_status_t hf_vessel_load(const char *path, hf_vessel_t *out, char *err, size_t err_len);

/// As hf_vessel_load, from an already parsed document (a tool that reads its own tables from the
/// same file parses it once). Messages use doc->source as the file name. HF_PORT_E_ARG for a
/// NULL doc or out.
hf_port_status_t hf_vessel_from_toml(const hf_toml_doc_t *doc, hf_vessel_t *out, char *err,
                                     size_t err_len);

/// Name of an allocation method as written in vessel files: "auto", "walsh", "minpower";
/// "?" for an unknown value.
const char *hf_alloc_method_str(hf_alloc_method_t m);

#ifdef __cplusplus
}
#endif
#endif
