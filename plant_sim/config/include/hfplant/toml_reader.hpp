/// @file toml_reader.hpp
/// Strict, schema-checked reading of the plant simulator's TOML files (vessel and scenario
/// files) on top of toml++ (the plant's own parser; it shares no code with the firmware's).
/// Every problem is an Error "file:line: table.key: what is wrong": unknown tables and keys,
/// inline tables, non-decimal integers, wrong types, NaN/inf, values out of range, missing
/// required keys. Not thread-safe per object; objects are independent.
#pragma once

#include "hfplant/error.hpp"

#include <toml++/toml.h>

#include <cstddef>
#include <cstdint>
#include <limits>
#include <set>
#include <string>
#include <vector>

namespace hfplant
{

/// Allowed interval of a number: from lo to hi, either end open or closed; infinite ends
/// mean "no bound".
struct Range {
    double lo = -std::numeric_limits<double>::infinity();
    double hi = std::numeric_limits<double>::infinity();
    bool lo_open = false;
    bool hi_open = false;

    /// Any finite number.
    static Range any();
    /// > 0.
    static Range positive();
    /// >= 0.
    static Range nonneg();
    /// [lo, hi].
    static Range closed(double lo, double hi);
    /// (0, 1].
    static Range frac();
    /// True when v (finite) lies in the range.
    bool contains(double v) const;
    /// "must be > 0 (got -3)" for a one-sided range, "-3 out of range [0, 100]" for a
    /// two-sided one.
    std::string describe(double v) const;
};

/// One table of a file's schema: its dotted path ("environment.wind", "thruster"; "" is the
/// top level), whether it is an [[array of tables]], and the keys it may hold. A sub-table is
/// an entry of its own.
struct TableSchema {
    std::string path;
    bool array = false;
    std::vector<std::string> keys;
};

class TomlFile;

/// Typed, checked access to one table of a TomlFile. Reading a key marks it used; finish()
/// refuses the keys that were not read. A reader of an absent table has present() false:
/// its optional reads give the default, its required reads throw "missing table".
class TableReader
{
  public:
    /// `name` is the table as messages print it ("vessel", "thruster[2]", "" for the top level).
    TableReader(const TomlFile &file, const toml::table *table, std::string name);

    /// The table exists in the file.
    bool present() const
    {
        return table_ != nullptr;
    }
    /// The key exists (any type).
    bool has(const char *key) const;
    /// Line of the table header (0 if absent / unknown).
    uint32_t line() const;
    /// Line of the key (0 if absent).
    uint32_t key_line(const char *key) const;
    /// The table name as printed in messages.
    const std::string &name() const
    {
        return name_;
    }
    /// "file:line: table.key" (key nullptr: the table and its header line).
    std::string where(const char *key) const;
    /// Throw Error(where(key) + ": " + what).
    [[noreturn]] void fail(const char *key, const std::string &what) const;

    /// A required finite number in r (integers are accepted and converted).
    double num(const char *key, const Range &r) const;
    /// An optional finite number in r; dflt when absent.
    double num_or(const char *key, const Range &r, double dflt) const;
    /// A required array of n_min..n_max finite numbers, each in r.
    std::vector<double> vec(const char *key, std::size_t n_min, std::size_t n_max,
                            const Range &r) const;
    /// The same, optional: empty when absent.
    std::vector<double> vec_or_empty(const char *key, std::size_t n_min, std::size_t n_max,
                                     const Range &r) const;
    /// A required string; max_len > 0: 1..max_len characters.
    std::string str(const char *key, std::size_t max_len = 0) const;
    /// An optional string; dflt when absent.
    std::string str_or(const char *key, const std::string &dflt) const;
    /// A required boolean.
    bool flag(const char *key) const;
    /// An optional boolean; dflt when absent.
    bool flag_or(const char *key, bool dflt) const;
    /// A required integer (no float, no hex/octal/binary) in lo..hi.
    int64_t integer(const char *key, int64_t lo, int64_t hi) const;
    /// Refuse any key of this table that was not read ("unknown key").
    void finish() const;

  private:
    const toml::node *get(const char *key) const;
    const toml::node &need(const char *key) const;
    double number(const char *key, const toml::node &n, const Range &r) const;

    const TomlFile *file_;
    const toml::table *table_;
    std::string name_;
    mutable std::set<std::string> used_;
};

/// A TOML file parsed with toml++.
class TomlFile
{
  public:
    /// Read and parse `path`. `doc` names the document describing the format (used in the
    /// "unknown key" hint, e.g. "docs/scenarios.md"). Throws Error("path: cannot read: why")
    /// or Error("path:line: syntax problem") (toml++'s description).
    TomlFile(std::string path, std::string doc);

    /// The file name as given.
    const std::string &path() const
    {
        return path_;
    }
    /// The format document named in hints.
    const std::string &doc() const
    {
        return doc_;
    }
    /// The parsed top-level table.
    const toml::table &root() const
    {
        return root_;
    }
    /// Refuse every table, array of tables and key that `schema` does not list, inline tables,
    /// and tables where [[arrays of tables]] belong (and the reverse). Of several problems the
    /// one earliest in the file is reported. A top-level table named `skip` (if not empty) is
    /// left to its owner (the [plant] tables of a vessel file). Throws Error.
    void check_schema(const std::vector<TableSchema> &schema, const std::string &skip = {}) const;
    /// Reader of the table at a dotted path ("environment.wind"); "" is the top level.
    TableReader table(const std::string &path) const;
    /// The same; throws Error("file: name: missing table [name]") when absent.
    TableReader need_table(const std::string &path) const;
    /// Readers of the elements of the [[path]] array of tables (named "path[i]"); empty if
    /// absent.
    std::vector<TableReader> array(const std::string &path) const;

  private:
    const toml::node *find(const std::string &path) const;
    std::string path_;
    std::string doc_;
    toml::table root_;
};

/// The TOML type name of a node for messages ("string", "integer", "float", "boolean", "array",
/// "table", "date", "time", "date-time").
const char *toml_type_name(const toml::node &n);

} // namespace hfplant
