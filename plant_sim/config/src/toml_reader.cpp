// Schema-checked TOML reading on toml++ (see toml_reader.hpp).
#include "hfplant/toml_reader.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <utility>

namespace hfplant
{

namespace
{

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Largest file accepted (a vessel file is about 20 KB).
constexpr std::streamoff kMaxFileBytes = std::streamoff{16} * 1024 * 1024;

std::string fmt_g(double v)
{
    char b[40];
    (void)std::snprintf(b, sizeof b, "%g", v);
    return b;
}

std::string nonfinite_text(double v)
{
    return std::isnan(v) ? "nan" : (v > 0.0 ? "inf" : "-inf");
}

uint32_t line_of(const toml::node &n)
{
    return static_cast<uint32_t>(n.source().begin.line);
}

bool non_decimal(const toml::node &n)
{
    const auto *i = n.as_integer();
    if (i == nullptr) {
        return false;
    }
    const toml::value_flags f = i->flags();
    return (f & (toml::value_flags::format_as_hexadecimal | toml::value_flags::format_as_octal |
                 toml::value_flags::format_as_binary)) != toml::value_flags::none;
}

/// "a string", "an integer", ... for messages.
std::string a_type(const toml::node &n)
{
    const std::string t = toml_type_name(n);
    return (t == "integer" || t == "array" ? "an " : "a ") + t;
}

struct Problem {
    uint32_t line;
    std::string text;
};

const TableSchema *find_schema(const std::vector<TableSchema> &schema, const std::string &path,
                               bool array)
{
    for (const TableSchema &s : schema) {
        if (s.path == path && s.array == array) {
            return &s;
        }
    }
    return nullptr;
}

class SchemaWalk
{
  public:
    SchemaWalk(const TomlFile &f, const std::vector<TableSchema> &schema, std::string skip)
        : f_(f), schema_(schema), skip_(std::move(skip))
    {
    }

    void table(const toml::table &t, const std::string &path, const std::string &label,
               const TableSchema *s)
    {
        for (auto &&[k, v] : t) {
            const std::string key(k.str());
            const std::string full = path.empty() ? key : path + "." + key;
            const std::string shown = label.empty() ? key : label + "." + key;
            const uint32_t line = line_of(v);
            if (path.empty() && !skip_.empty() && key == skip_) {
                continue;
            }
            if (const toml::table *sub = v.as_table()) {
                if (sub->is_inline()) {
                    add(line, shown,
                        "inline tables {...} are not accepted: write a [" + full + "] table");
                    continue;
                }
                const TableSchema *cs = find_schema(schema_, full, false);
                if (cs == nullptr) {
                    add(line, shown,
                        find_schema(schema_, full, true) != nullptr
                            ? "must be an [[array of tables]] ([[" + full + "]])"
                            : "unknown table (see " + f_.doc() + ")");
                    continue;
                }
                table(*sub, full, shown, cs);
            } else if (v.is_array_of_tables()) {
                const TableSchema *cs = find_schema(schema_, full, true);
                if (cs == nullptr) {
                    add(line, shown,
                        find_schema(schema_, full, false) != nullptr
                            ? "must be a [table], not an [[array of tables]]"
                            : "unknown array of tables (see " + f_.doc() + ")");
                    continue;
                }
                const toml::array &arr = *v.as_array();
                for (std::size_t i = 0; i < arr.size(); ++i) {
                    const toml::table &e = *arr[i].as_table();
                    const std::string el = shown + "[" + std::to_string(i) + "]";
                    if (e.is_inline()) {
                        add(line_of(e), el,
                            "inline tables {...} are not accepted: write [[" + full + "]]");
                        continue;
                    }
                    table(e, full + "[]", el, cs);
                }
            } else {
                const bool known =
                    s != nullptr && std::find(s->keys.begin(), s->keys.end(), key) != s->keys.end();
                if (!known) {
                    add(line, shown,
                        path.empty() ? "unknown key (keys belong in a [table])"
                                     : "unknown key (misspelt? see " + f_.doc() + ")");
                }
            }
        }
    }

    void raise() const
    {
        if (problems_.empty()) {
            return;
        }
        const auto first =
            std::min_element(problems_.begin(), problems_.end(),
                             [](const Problem &a, const Problem &b) { return a.line < b.line; });
        throw Error(first->text);
    }

  private:
    void add(uint32_t line, const std::string &shown, const std::string &what)
    {
        problems_.push_back({line, f_.path() +
                                       (line > 0 ? ":" + std::to_string(line) : std::string()) +
                                       ": " + shown + ": " + what});
    }

    const TomlFile &f_;
    const std::vector<TableSchema> &schema_;
    std::string skip_;
    std::vector<Problem> problems_;
};

} // namespace

// ---- Range -----------------------------------------------------------------------------------

Range Range::any()
{
    return Range{};
}

Range Range::positive()
{
    return Range{0.0, kInf, true, false};
}

Range Range::nonneg()
{
    return Range{0.0, kInf, false, false};
}

Range Range::closed(double lo, double hi)
{
    return Range{lo, hi, false, false};
}

Range Range::frac()
{
    return Range{0.0, 1.0, true, false};
}

bool Range::contains(double v) const
{
    const bool above = lo_open ? v > lo : v >= lo;
    const bool below = hi_open ? v < hi : v <= hi;
    return above && below;
}

std::string Range::describe(double v) const
{
    const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
    if (has_lo && has_hi) {
        return fmt_g(v) + " out of range " + (lo_open ? "(" : "[") + fmt_g(lo) + ", " + fmt_g(hi) +
               (hi_open ? ")" : "]");
    }
    std::string s = "must be ";
    if (has_lo) {
        s += std::string(lo_open ? "> " : ">= ") + fmt_g(lo);
    } else if (has_hi) {
        s += std::string(hi_open ? "< " : "<= ") + fmt_g(hi);
    } else {
        s += "finite";
    }
    return s + " (got " + fmt_g(v) + ")";
}

const char *toml_type_name(const toml::node &n)
{
    switch (n.type()) {
    case toml::node_type::string:
        return "string";
    case toml::node_type::integer:
        return "integer";
    case toml::node_type::floating_point:
        return "float";
    case toml::node_type::boolean:
        return "boolean";
    case toml::node_type::array:
        return "array";
    case toml::node_type::table:
        return "table";
    case toml::node_type::date:
        return "date";
    case toml::node_type::time:
        return "time";
    case toml::node_type::date_time:
        return "date-time";
    case toml::node_type::none:
        break;
    }
    return "value";
}

// ---- TableReader -----------------------------------------------------------------------------

TableReader::TableReader(const TomlFile &file, const toml::table *table, std::string name)
    : file_(&file), table_(table), name_(std::move(name))
{
}

const toml::node *TableReader::get(const char *key) const
{
    used_.insert(key);
    return table_ != nullptr ? table_->get(key) : nullptr;
}

bool TableReader::has(const char *key) const
{
    return table_ != nullptr && table_->get(key) != nullptr;
}

uint32_t TableReader::line() const
{
    return table_ != nullptr ? line_of(*table_) : 0U;
}

uint32_t TableReader::key_line(const char *key) const
{
    const toml::node *n = table_ != nullptr ? table_->get(key) : nullptr;
    return n != nullptr ? line_of(*n) : 0U;
}

std::string TableReader::where(const char *key) const
{
    const uint32_t ln = key != nullptr && has(key) ? key_line(key) : line();
    std::string s = file_->path();
    if (ln > 0) {
        s += ":" + std::to_string(ln);
    }
    std::string field = name_;
    if (key != nullptr) {
        field += (field.empty() ? "" : ".") + std::string(key);
    }
    return s + ": " + field;
}

void TableReader::fail(const char *key, const std::string &what) const
{
    throw Error(where(key) + ": " + what);
}

const toml::node &TableReader::need(const char *key) const
{
    const toml::node *n = get(key);
    if (table_ == nullptr) {
        throw Error(file_->path() + ": " + name_ + ": missing table [" + name_ + "]");
    }
    if (n == nullptr) {
        fail(nullptr, std::string("missing key '") + key + "'");
    }
    return *n;
}

double TableReader::number(const char *key, const toml::node &n, const Range &r) const
{
    double v = 0.0;
    if (const auto *i = n.as_integer()) {
        if (non_decimal(n)) {
            fail(key, "hexadecimal, octal and binary integers are not accepted");
        }
        v = static_cast<double>(i->get());
    } else if (const auto *f = n.as_floating_point()) {
        v = f->get();
    } else {
        fail(key, "must be a number, not " + a_type(n));
    }
    if (!std::isfinite(v)) {
        fail(key, "must be finite (got " + nonfinite_text(v) + ")");
    }
    if (!r.contains(v)) {
        fail(key, r.describe(v));
    }
    return v;
}

double TableReader::num(const char *key, const Range &r) const
{
    return number(key, need(key), r);
}

double TableReader::num_or(const char *key, const Range &r, double dflt) const
{
    const toml::node *n = get(key);
    return n != nullptr ? number(key, *n, r) : dflt;
}

std::vector<double> TableReader::vec(const char *key, std::size_t n_min, std::size_t n_max,
                                     const Range &r) const
{
    const toml::node &n = need(key);
    const toml::array *a = n.as_array();
    if (a == nullptr) {
        fail(key, "must be an array of numbers, not " + a_type(n));
    }
    if (a->size() < n_min || a->size() > n_max) {
        fail(key, "has " + std::to_string(a->size()) + " elements, expected " +
                      (n_min == n_max ? std::to_string(n_min)
                                      : std::to_string(n_min) + ".." + std::to_string(n_max)));
    }
    std::vector<double> out;
    out.reserve(a->size());
    for (std::size_t i = 0; i < a->size(); ++i) {
        const toml::node &e = (*a)[i];
        const std::string el = "element " + std::to_string(i);
        double v = 0.0;
        if (const auto *iv = e.as_integer()) {
            if (non_decimal(e)) {
                fail(key, el + ": hexadecimal, octal and binary integers are not accepted");
            }
            v = static_cast<double>(iv->get());
        } else if (const auto *fv = e.as_floating_point()) {
            v = fv->get();
        } else {
            fail(key, el + " must be a number, not " + a_type(e));
        }
        if (!std::isfinite(v)) {
            fail(key, el + " must be finite (got " + nonfinite_text(v) + ")");
        }
        if (!r.contains(v)) {
            fail(key, el + ": " + r.describe(v));
        }
        out.push_back(v);
    }
    return out;
}

std::vector<double> TableReader::vec_or_empty(const char *key, std::size_t n_min, std::size_t n_max,
                                              const Range &r) const
{
    return get(key) != nullptr ? vec(key, n_min, n_max, r) : std::vector<double>{};
}

std::string TableReader::str(const char *key, std::size_t max_len) const
{
    const toml::node &n = need(key);
    const auto *s = n.as_string();
    if (s == nullptr) {
        fail(key, "must be a string, not " + a_type(n));
    }
    const std::string v = s->get();
    if (max_len > 0 && (v.empty() || v.size() > max_len)) {
        fail(key, "must have 1.." + std::to_string(max_len) + " characters (got " +
                      std::to_string(v.size()) + ")");
    }
    return v;
}

std::string TableReader::str_or(const char *key, const std::string &dflt) const
{
    return get(key) != nullptr ? str(key) : dflt;
}

bool TableReader::flag(const char *key) const
{
    const toml::node &n = need(key);
    const auto *b = n.as_boolean();
    if (b == nullptr) {
        fail(key, "must be true or false, not " + a_type(n));
    }
    return b->get();
}

bool TableReader::flag_or(const char *key, bool dflt) const
{
    return get(key) != nullptr ? flag(key) : dflt;
}

int64_t TableReader::integer(const char *key, int64_t lo, int64_t hi) const
{
    const toml::node &n = need(key);
    const auto *i = n.as_integer();
    if (i == nullptr) {
        fail(key, "must be an integer, not " + a_type(n));
    }
    if (non_decimal(n)) {
        fail(key, "hexadecimal, octal and binary integers are not accepted");
    }
    const int64_t v = i->get();
    if (v < lo || v > hi) {
        fail(key, "must be in " + std::to_string(lo) + ".." + std::to_string(hi) + " (got " +
                      std::to_string(v) + ")");
    }
    return v;
}

void TableReader::finish() const
{
    if (table_ == nullptr) {
        return;
    }
    std::string first;
    uint32_t first_line = 0;
    for (auto &&[k, v] : *table_) {
        if (v.is_table() || v.is_array_of_tables()) {
            continue; // sub-tables are checked by the schema
        }
        const std::string key(k.str());
        if (used_.count(key) == 0 && (first.empty() || line_of(v) < first_line)) {
            first = key;
            first_line = line_of(v);
        }
    }
    if (!first.empty()) {
        fail(first.c_str(), "unknown key (misspelt? see " + file_->doc() + ")");
    }
}

// ---- TomlFile --------------------------------------------------------------------------------

namespace
{

/// A quote at t[i] can open a TOML string: at a line's start, after a blank, '=', '[', '{', ','
/// or '.'. Inside a bare token (`1"x"`) toml++ is still reading the token, not a string.
bool opens_string(const std::string &t, std::size_t i)
{
    if (i == 0) {
        return true;
    }
    const char p = t[i - 1];
    return p == '\n' || p == '\r' || p == ' ' || p == '\t' || p == '=' || p == '[' || p == '{' ||
           p == ',' || p == '.';
}

/// toml++ 3.x reaches __builtin_unreachable (undefined behaviour; found by tests/fuzz, reproducer
/// fuzz_plant_scenario-nonascii_outside_string) when it meets some non-ASCII characters
/// (U+00A1..U+0499, U+FB26..U+FEFE) where whitespace may stand. TOML allows non-ASCII text only
/// in strings and comments, so such a file is invalid anyway: refuse it first. Returns 0, or the
/// 1-based line of the first non-ASCII byte outside a string or comment.
std::size_t non_ascii_outside_strings(const std::string &t)
{
    enum class St { Code, Comment, Basic, Literal, MlBasic, MlLiteral };
    St st = St::Code;
    std::size_t line = 1;
    for (std::size_t i = 0; i < t.size(); ++i) {
        const unsigned char c = static_cast<unsigned char>(t[i]);
        if (c == '\n') {
            ++line;
            if (st == St::Comment || st == St::Basic || st == St::Literal) {
                st = St::Code; // an unterminated one-line string: toml++ reports it
            }
            continue;
        }
        switch (st) {
        case St::Code:
            if (c >= 0x80U) {
                return line;
            }
            if (c == '#') {
                st = St::Comment;
            } else if (c == '"' && opens_string(t, i)) {
                st = t.compare(i, 3, "\"\"\"") == 0 ? St::MlBasic : St::Basic;
                i += st == St::MlBasic ? 2U : 0U;
            } else if (c == '\'' && opens_string(t, i)) {
                st = t.compare(i, 3, "\'\'\'") == 0 ? St::MlLiteral : St::Literal;
                i += st == St::MlLiteral ? 2U : 0U;
            }
            break;
        case St::Comment:
            break;
        case St::Basic:
        case St::MlBasic:
            if (c == '\\') {
                if (i + 1 < t.size() && t[i + 1] != '\n') {
                    ++i; // the escaped character
                }
            } else if (st == St::Basic && c == '"') {
                st = St::Code;
            } else if (st == St::MlBasic && t.compare(i, 3, "\"\"\"") == 0) {
                st = St::Code;
                i += 2;
            }
            break;
        case St::Literal:
            if (c == '\'') {
                st = St::Code;
            }
            break;
        case St::MlLiteral:
            if (t.compare(i, 3, "\'\'\'") == 0) {
                st = St::Code;
                i += 2;
            }
            break;
        }
    }
    return 0;
}

} // namespace

TomlFile::TomlFile(std::string path, std::string doc) : path_(std::move(path)), doc_(std::move(doc))
{
    std::ifstream in(path_, std::ios::binary);
    if (!in) {
        throw Error(path_ + ": cannot read: " + std::strerror(errno));
    }
    in.seekg(0, std::ios::end);
    const std::streamoff size = in.tellg();
    if (size < 0 || size > kMaxFileBytes) {
        throw Error(path_ + ": cannot read: not a regular file or larger than 16 MB");
    }
    in.seekg(0, std::ios::beg);
    std::ostringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    if (text.find('\0') != std::string::npos) {
        throw Error(path_ + ": NUL byte in the file (not a TOML text file)");
    }
    if (const std::size_t ln = non_ascii_outside_strings(text)) {
        throw Error(path_ + ":" + std::to_string(ln) +
                    ": non-ASCII character outside a string or comment (not valid TOML)");
    }
    try {
        root_ = toml::parse(text, path_);
    } catch (const toml::parse_error &e) {
        const auto ln = e.source().begin.line;
        throw Error(path_ + (ln > 0 ? ":" + std::to_string(ln) : std::string()) + ": " +
                    std::string(e.description()));
    }
}

const toml::node *TomlFile::find(const std::string &path) const
{
    if (path.empty()) {
        return &root_;
    }
    const toml::table *t = &root_;
    const toml::node *n = nullptr;
    std::size_t pos = 0;
    while (true) {
        const std::size_t dot = path.find('.', pos);
        const std::string part = path.substr(pos, dot == std::string::npos ? dot : dot - pos);
        n = t->get(part);
        if (n == nullptr || dot == std::string::npos) {
            return n;
        }
        t = n->as_table();
        if (t == nullptr) {
            return nullptr;
        }
        pos = dot + 1;
    }
}

TableReader TomlFile::table(const std::string &path) const
{
    const toml::node *n = find(path);
    return TableReader(*this, n != nullptr ? n->as_table() : nullptr, path);
}

TableReader TomlFile::need_table(const std::string &path) const
{
    TableReader r = table(path);
    if (!r.present()) {
        throw Error(path_ + ": " + path + ": missing table [" + path + "]");
    }
    return r;
}

std::vector<TableReader> TomlFile::array(const std::string &path) const
{
    std::vector<TableReader> out;
    const toml::node *n = find(path);
    const toml::array *a = n != nullptr && n->is_array_of_tables() ? n->as_array() : nullptr;
    if (a == nullptr) {
        return out;
    }
    for (std::size_t i = 0; i < a->size(); ++i) {
        out.emplace_back(*this, (*a)[i].as_table(), path + "[" + std::to_string(i) + "]");
    }
    return out;
}

void TomlFile::check_schema(const std::vector<TableSchema> &schema, const std::string &skip) const
{
    SchemaWalk w(*this, schema, skip);
    w.table(root_, "", "", find_schema(schema, "", false));
    w.raise();
}

} // namespace hfplant
