/// @file hf_toml.h
/// A strict TOML-subset parser for vessel and scenario files (C99, no global state).
///
/// The accepted subset (every file accepted here is valid TOML 1.0, so Python's tomllib reads the
/// same files; anything outside the subset is refused with "file:line: message"):
///  - comments `# ...` to the end of a line; blank lines; LF or CRLF line ends.
///  - `[table]` and dotted `[a.b.c]` headers of bare keys (A-Z a-z 0-9 _ -), spaces allowed
///    around the dots; `[[array_of_tables]]` (also dotted). A table may be defined once; a table
///    named by a prefix of a header (`a` in `[a.b]`) is created implicitly and may be defined
///    later. Sub-tables of array-of-tables elements (`[[t]]` then `[t.sub]`) are refused.
///  - `key = value` with a bare key (dotted and quoted keys are refused). Keys are unique in
///    their table and may not collide with a sub-table name.
///  - values: integers (decimal, optional sign, `_` between digits, no leading zero, 64-bit),
///    floats (`1.5`, `-2.0e-3`, `1e5`, `+inf`, `-inf`, `inf`, `nan`, `+nan`, `-nan`: the
///    non-finite literals are parsed so that the caller can refuse them with a clear message),
///    basic strings `"..."` (escapes \" \\ \b \t \n \f \r \uXXXX \UXXXXXXXX), literal strings
///    `'...'`, `true` / `false`, and flat arrays of numbers `[1.0, 2, -3e4]` (may span lines,
///    contain comments and end with a comma; `[]` is an empty array).
///  - refused: multi-line strings, inline tables, dates and times, hex/octal/binary integers,
///    nested or non-numeric arrays.
///
/// Memory: the document is a caller-owned struct with fixed capacities (below); nothing is
/// allocated except the file buffer inside hf_toml_load (freed before it returns). A document
/// is about 100 KB: make it static or allocate it, not a stack local on small stacks.
/// C++ callers: the header has extern "C" guards.
#ifndef HF_TOML_H
#define HF_TOML_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "hf_port_status.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Capacity: tables (explicit, implicit and array-of-tables elements, plus the root).
#define HF_TOML_MAX_TABLES 128
/// Capacity: key = value entries in the whole document.
#define HF_TOML_MAX_ENTRIES 1024
/// Capacity: numbers in all arrays of the document together.
#define HF_TOML_MAX_ARRAY_NUMBERS 4096
/// Capacity: bytes of key names, table names and string values (NUL-terminated each).
#define HF_TOML_STRPOOL_BYTES 32768
/// Largest file hf_toml_load reads, bytes.
#define HF_TOML_MAX_FILE_BYTES (1024L * 1024L)

/// Sizes and sentinels of the structs below.
enum {
    HF_TOML_SOURCE_CAP = 256, ///< bytes of hf_toml_doc_t.source (longer names are truncated)
    HF_TOML_NO_TABLE = -1,    ///< table index "none" (lookups that find nothing)
    HF_TOML_PLAIN_TABLE = -1  ///< hf_toml_table_t.aot_index of a table that is no array element
};

/// Results are hf_port_status_t (hf_port_status.h), the port's one status type: HF_PORT_OK;
/// HF_PORT_E_SYNTAX (not in the accepted subset / not valid TOML); HF_PORT_E_IO (the file cannot
/// be opened or read); HF_PORT_E_NOMEM (no memory for the file buffer); HF_PORT_E_CAPACITY (a
/// compile-time capacity above is exceeded, the file size included); HF_PORT_E_MISSING (lookup:
/// no such table or key); HF_PORT_E_TYPE (lookup: the value has another type); HF_PORT_E_ARG (a
/// NULL pointer or an invalid table index).
///
/// Deprecated names of the former TOML-only codes, kept while tests/cli/hf_toml_dump.c still uses
/// them; new code uses the HF_PORT_ names. (Their values changed with the merge: compare by name,
/// never by number.)
typedef hf_port_status_t hf_toml_status_t;
#define HF_TOML_OK         HF_PORT_OK
#define HF_TOML_E_SYNTAX   HF_PORT_E_SYNTAX
#define HF_TOML_E_IO       HF_PORT_E_IO
#define HF_TOML_E_CAPACITY HF_PORT_E_CAPACITY
#define HF_TOML_E_MISSING  HF_PORT_E_MISSING
#define HF_TOML_E_TYPE     HF_PORT_E_TYPE
#define HF_TOML_E_ARG      HF_PORT_E_ARG

/// Value types.
typedef enum {
    HF_TOML_INT = 0,   ///< integer literal; `num` holds it as a double as well
    HF_TOML_FLOAT = 1, ///< float literal, possibly inf or nan
    HF_TOML_BOOL = 2,
    HF_TOML_STRING = 3,
    HF_TOML_ARRAY = 4 ///< flat array of numbers
} hf_toml_type_t;

/// One key = value entry (read-only for users; use the accessors).
typedef struct {
    int32_t table; ///< index of the owning table
    uint32_t key;  ///< offset of the key name in the string pool
    uint32_t line; ///< 1-based line of the key
    hf_toml_type_t type;
    double num;       ///< INT, FLOAT: the value
    int64_t i64;      ///< INT: the exact value
    bool b;           ///< BOOL
    uint32_t str;     ///< STRING: offset in the string pool
    uint32_t arr_off; ///< ARRAY: first number in the array pool
    uint32_t arr_len; ///< ARRAY: number of elements
} hf_toml_entry_t;

/// One table.
typedef struct {
    uint32_t name;     ///< offset of the full dotted name in the string pool ("" = root)
    uint32_t line;     ///< 1-based line of the header (0 for the root and implicit tables)
    int32_t aot_index; ///< HF_TOML_PLAIN_TABLE, else the element index in its array
    bool implicit;     ///< created by a longer header, not (yet) defined itself
} hf_toml_table_t;

/// A parsed document. Caller-owned; fill with hf_toml_parse or hf_toml_load.
typedef struct {
    char source[HF_TOML_SOURCE_CAP]; ///< file name used in messages
    uint32_t n_tables;
    hf_toml_table_t tables[HF_TOML_MAX_TABLES];
    uint32_t n_entries;
    hf_toml_entry_t entries[HF_TOML_MAX_ENTRIES];
    uint32_t n_numbers;
    double numbers[HF_TOML_MAX_ARRAY_NUMBERS];
    uint32_t pool_used;
    char pool[HF_TOML_STRPOOL_BYTES];
} hf_toml_doc_t;

/// Parse `len` bytes of text (need not be NUL-terminated) into doc, replacing its contents.
/// `source_name` (may be NULL) is used as the file name in messages. On error, err receives
/// "source:line: what is wrong" (truncated to err_len, always NUL-terminated if err_len > 0)
/// and doc holds what was parsed before the error. Cost: O(len * entries) for duplicate checks.
hf_port_status_t hf_toml_parse(hf_toml_doc_t *doc, const char *text, size_t len,
                               const char *source_name, char *err, size_t err_len);

/// Read the file at path and parse it (see hf_toml_parse). Besides the parse results it returns
/// HF_PORT_E_IO for a file that cannot be opened or read ("path: cannot open: <strerror>",
/// "path: read error (is it a directory?)"), HF_PORT_E_CAPACITY for a file larger than
/// HF_TOML_MAX_FILE_BYTES, HF_PORT_E_NOMEM if the file buffer cannot be allocated and
/// HF_PORT_E_ARG for a NULL doc or path.
hf_port_status_t hf_toml_load(hf_toml_doc_t *doc, const char *path, char *err, size_t err_len);

/// Index of the plain (non-array) table with this full dotted name ("" = root, always 0),
/// including implicit tables; HF_TOML_NO_TABLE if there is none or the name is an array of
/// tables.
int32_t hf_toml_table(const hf_toml_doc_t *doc, const char *name);

/// Number of elements of the array of tables `name` (0 if none).
uint32_t hf_toml_aot_len(const hf_toml_doc_t *doc, const char *name);

/// Table index of element k of the array of tables `name`, or HF_TOML_NO_TABLE.
int32_t hf_toml_aot_at(const hf_toml_doc_t *doc, const char *name, uint32_t k);

/// Number of tables (root, implicit and array elements included); indices are 0..count-1.
uint32_t hf_toml_table_count(const hf_toml_doc_t *doc);
/// Full dotted name of table t ("" for the root), or NULL for an invalid index.
const char *hf_toml_table_name(const hf_toml_doc_t *doc, int32_t t);
/// Header line of table t (0 for root/implicit or an invalid index).
uint32_t hf_toml_table_line(const hf_toml_doc_t *doc, int32_t t);
/// Element index of table t in its array of tables; HF_TOML_PLAIN_TABLE for a plain table or an
/// invalid index.
int32_t hf_toml_table_aot_index(const hf_toml_doc_t *doc, int32_t t);

/// Number of keys directly in table t (0 for an invalid index).
uint32_t hf_toml_key_count(const hf_toml_doc_t *doc, int32_t t);
/// The i-th key of table t in file order and its line (line may be NULL); NULL if out of range.
/// Use it to find unknown keys: enumerate and compare against the keys you accept.
const char *hf_toml_key_at(const hf_toml_doc_t *doc, int32_t t, uint32_t i, uint32_t *line);

/// The entry of key in table t, or NULL.
const hf_toml_entry_t *hf_toml_get(const hf_toml_doc_t *doc, int32_t t, const char *key);

/// Number (integer or float, inf/nan included) of key in table t. Returns HF_PORT_E_MISSING,
/// HF_PORT_E_TYPE (not a number) or HF_PORT_E_ARG; *out is untouched on error.
hf_port_status_t hf_toml_get_number(const hf_toml_doc_t *doc, int32_t t, const char *key,
                                    double *out);
/// Integer literal of key in table t (a float such as 1.0 is HF_PORT_E_TYPE).
hf_port_status_t hf_toml_get_int(const hf_toml_doc_t *doc, int32_t t, const char *key,
                                 int64_t *out);
/// Boolean of key in table t.
hf_port_status_t hf_toml_get_bool(const hf_toml_doc_t *doc, int32_t t, const char *key, bool *out);
/// String of key in table t; *out points into the document (valid while doc lives).
hf_port_status_t hf_toml_get_string(const hf_toml_doc_t *doc, int32_t t, const char *key,
                                    const char **out);
/// Array of numbers of key in table t; *vals points into the document, *n is its length.
hf_port_status_t hf_toml_get_array(const hf_toml_doc_t *doc, int32_t t, const char *key,
                                   const double **vals, uint32_t *n);

/// Line of key in table t, or 0 if absent.
uint32_t hf_toml_key_line(const hf_toml_doc_t *doc, int32_t t, const char *key);

/// Name of a value type ("integer", "float", "boolean", "string", "array").
const char *hf_toml_type_str(hf_toml_type_t type);

#ifdef __cplusplus
}
#endif
#endif
