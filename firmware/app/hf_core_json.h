/// @file hf_core_json.h
/// A tiny streaming JSON writer for the hf-core CLI: stable key order (the caller's), two-space
/// indentation, numbers printed with the shortest of "%.15g".."%.17g" that reads back as the same
/// double (a float build's values are widened first), non-finite numbers written as null. No heap.
#ifndef HF_CORE_JSON_H
#define HF_CORE_JSON_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

/// Deepest nesting the writer tracks.
#define HF_JSON_MAX_DEPTH 16

/// Writer state (caller-owned). Initialise with hf_json_init.
typedef struct {
    FILE *f;
    int depth;
    bool first[HF_JSON_MAX_DEPTH]; ///< no member written yet at this level
    bool after_key;                ///< a key was written, its value comes next
    bool overflow;                 ///< nesting deeper than HF_JSON_MAX_DEPTH was attempted
} hf_json_t;

/// Start writing to f (not owned).
void hf_json_init(hf_json_t *self, FILE *f);
/// Open / close an object; an open follows a key or is an array element / the document.
void hf_json_begin_object(hf_json_t *self);
void hf_json_end_object(hf_json_t *self);
/// Open / close an array.
void hf_json_begin_array(hf_json_t *self);
void hf_json_end_array(hf_json_t *self);
/// Write an object key (escaped); the next call writes its value.
void hf_json_key(hf_json_t *self, const char *key);
/// Values. Strings are escaped (", \, control characters as \u00XX).
void hf_json_str(hf_json_t *self, const char *s);
void hf_json_num(hf_json_t *self, double v);
void hf_json_int(hf_json_t *self, long long v);
void hf_json_bool(hf_json_t *self, bool v);
void hf_json_null(hf_json_t *self);
/// An array of n numbers on one line.
void hf_json_num_array(hf_json_t *self, const double *v, uint32_t n);
/// End the document (newline). Returns false if a write failed or nesting overflowed.
bool hf_json_finish(hf_json_t *self);

#endif
