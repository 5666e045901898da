/// @file hf_port_status.h
/// The one status type of the port layer's file readers (hf_toml.h, hf_vessel_load.h).
///
/// 0 is success, errors are negative. The codes the core also has keep the core's values
/// (HF_PORT_E_ARG == HF_E_ARG, ... HF_PORT_E_CAPACITY == HF_E_CAPACITY, by definition below), so
/// a core status passes through a port function unchanged (hf_port_status_from_core). The codes
/// that only the edges have (a file that cannot be read, a syntax error, a lookup that finds
/// nothing or another type) start at -32, below any core code.
///
/// An unreadable file is HF_PORT_E_IO, not HF_PORT_E_ARG: HF_PORT_E_ARG is a programming error
/// (a NULL pointer, an invalid table index), the others describe the input.
#ifndef HF_PORT_STATUS_H
#define HF_PORT_STATUS_H

#include "hf_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Port status codes (0 ok, negative errors).
typedef enum {
    HF_PORT_OK = HF_OK,
    /// A NULL pointer or an invalid table index: the caller's mistake, not the file's.
    HF_PORT_E_ARG = HF_E_ARG,
    /// A value outside its range, NaN or infinity where a finite number is required.
    HF_PORT_E_RANGE = HF_E_RANGE,
    /// Core: the configuration matrix has no Walsh structure (passed through).
    HF_PORT_E_NOT_WALSH = HF_E_NOT_WALSH,
    /// Core: a matrix that must be inverted is singular (passed through).
    HF_PORT_E_SINGULAR = HF_E_SINGULAR,
    /// The thrusters cannot act in surge, sway and yaw (rank of T < 3).
    HF_PORT_E_UNDERACTUATED = HF_E_UNDERACTUATED,
    /// An inconsistent configuration: unknown table or key, unknown type or method, duplicate id.
    HF_PORT_E_CONFIG = HF_E_CONFIG,
    /// A compile-time capacity is exceeded (tables, keys, strings, file size, thrusters).
    HF_PORT_E_CAPACITY = HF_E_CAPACITY,
    /// The file cannot be opened or read (missing, no permission, a directory).
    HF_PORT_E_IO = -32,
    /// Out of memory for the file buffer or the parse document.
    HF_PORT_E_NOMEM = -33,
    /// The text is not in the accepted TOML subset (or not valid TOML).
    HF_PORT_E_SYNTAX = -34,
    /// A required table or key is absent.
    HF_PORT_E_MISSING = -35,
    /// A value has another type than the one required (a string for a number, a float id, ...).
    HF_PORT_E_TYPE = -36
} hf_port_status_t;

/// A core status as a port status (the same value; total over hf_status_t).
hf_port_status_t hf_port_status_from_core(hf_status_t st);

/// Short English text for a status ("ok", "cannot read the file", ...); never NULL, "unknown
/// status" for a value that is not a code above.
const char *hf_port_status_str(hf_port_status_t st);

#ifdef __cplusplus
}
#endif
#endif
