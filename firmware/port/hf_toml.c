/// @file hf_toml.c
/// Strict TOML-subset parser (see hf_toml.h for the subset). One pass over the text with a
/// cursor; every refusal names the line. Semantics follow TOML 1.0 where the subset overlaps.
#include "hf_toml.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/// Longest dotted table name or key, bytes including the NUL.
#define NAME_MAX_LEN 256
/// Longest number token, bytes including the NUL.
#define NUM_MAX_LEN 128

typedef struct {
    hf_toml_doc_t *doc;
    const char *s;
    size_t n;
    size_t i;
    uint32_t line;
    int32_t cur;
    char *err;
    size_t err_len;
} parser_t;

#if defined(__GNUC__)
#define HF_PRINTF_LIKE(f, a) __attribute__((format(printf, f, a)))
#else
#define HF_PRINTF_LIKE(f, a)
#endif

static hf_port_status_t fail_at(parser_t *p, uint32_t line, hf_port_status_t st, const char *fmt,
                                ...) HF_PRINTF_LIKE(4, 5);

static hf_port_status_t fail_at(parser_t *p, uint32_t line, hf_port_status_t st, const char *fmt,
                                ...)
{
    if (p->err != NULL && p->err_len > 0) {
        int k = snprintf(p->err, p->err_len, "%s:%u: ", p->doc->source, (unsigned)line);
        if (k >= 0 && (size_t)k < p->err_len) {
            va_list ap;
            va_start(ap, fmt);
            (void)vsnprintf(p->err + k, p->err_len - (size_t)k, fmt, ap);
            va_end(ap);
        }
    }
    return st;
}

#define FAIL(p, ...) fail_at((p), (p)->line, HF_PORT_E_SYNTAX, __VA_ARGS__)

static const char *pool_str(const hf_toml_doc_t *doc, uint32_t off)
{
    return &doc->pool[off];
}

static bool pool_add(hf_toml_doc_t *doc, const char *str, size_t len, uint32_t *off)
{
    if (doc->pool_used + len + 1U > HF_TOML_STRPOOL_BYTES) {
        return false;
    }
    *off = doc->pool_used;
    memcpy(&doc->pool[doc->pool_used], str, len);
    doc->pool[doc->pool_used + len] = '\0';
    doc->pool_used += (uint32_t)(len + 1U);
    return true;
}

static int peek(const parser_t *p, size_t ahead)
{
    return p->i + ahead < p->n ? (unsigned char)p->s[p->i + ahead] : -1;
}

static bool is_bare(int c)
{
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-';
}

static void skip_ws(parser_t *p)
{
    while (peek(p, 0) == ' ' || peek(p, 0) == '\t') {
        p->i++;
    }
}

static bool at_eol(const parser_t *p)
{
    return peek(p, 0) == '\n' || (peek(p, 0) == '\r' && peek(p, 1) == '\n');
}

/// Consume a line end (caller checked at_eol).
static void eat_eol(parser_t *p)
{
    p->i += peek(p, 0) == '\r' ? 2U : 1U;
    p->line++;
}

static bool is_ctrl(int c)
{
    return (c >= 0 && c < 0x20 && c != '\t') || c == 0x7f;
}

/// Skip a comment (cursor on '#') up to, not including, the line end.
static hf_port_status_t skip_comment(parser_t *p)
{
    p->i++;
    while (p->i < p->n && !at_eol(p)) {
        if (is_ctrl(peek(p, 0))) {
            return FAIL(p, "control character 0x%02x in a comment", (unsigned)peek(p, 0));
        }
        p->i++;
    }
    return HF_PORT_OK;
}

/// After a statement: optional spaces and comment, then a line end or the end of the text.
static hf_port_status_t end_statement(parser_t *p)
{
    skip_ws(p);
    if (peek(p, 0) == '#') {
        hf_port_status_t st = skip_comment(p);
        if (st != HF_PORT_OK) {
            return st;
        }
    }
    if (p->i >= p->n) {
        return HF_PORT_OK;
    }
    if (!at_eol(p)) {
        int c = peek(p, 0);
        if (c >= 0x20 && c < 0x7f) {
            return FAIL(p, "expected the end of the line, found '%c'", c);
        }
        return FAIL(p, "expected the end of the line, found byte 0x%02x", (unsigned)c);
    }
    eat_eol(p);
    return HF_PORT_OK;
}

static hf_port_status_t parse_bare_key(parser_t *p, char *out, size_t cap, size_t *len)
{
    size_t k = 0;
    if (peek(p, 0) == '"' || peek(p, 0) == '\'') {
        return FAIL(p, "quoted keys are outside the accepted subset (use bare keys A-Za-z0-9_-)");
    }
    while (is_bare(peek(p, 0))) {
        if (k + 1U >= cap) {
            return FAIL(p, "key or table name longer than %u characters", (unsigned)(cap - 1U));
        }
        out[k++] = p->s[p->i++];
    }
    if (k == 0) {
        int c = peek(p, 0);
        if (c < 0 || at_eol(p)) {
            return FAIL(p, "expected a key, found the end of the line");
        }
        if (c >= 0x20 && c < 0x7f) {
            return FAIL(p, "expected a key, found '%c'", c);
        }
        return FAIL(p, "expected a key, found byte 0x%02x", (unsigned)c);
    }
    out[k] = '\0';
    *len = k;
    return HF_PORT_OK;
}

/* ---- tables ------------------------------------------------------------------------------- */

static int32_t find_table_any(const hf_toml_doc_t *doc, const char *name)
{
    for (uint32_t t = 0; t < doc->n_tables; ++t) {
        if (strcmp(pool_str(doc, doc->tables[t].name), name) == 0) {
            return (int32_t)t;
        }
    }
    return -1;
}

static const hf_toml_entry_t *find_entry(const hf_toml_doc_t *doc, int32_t t, const char *key)
{
    for (uint32_t e = 0; e < doc->n_entries; ++e) {
        if (doc->entries[e].table == t && strcmp(pool_str(doc, doc->entries[e].key), key) == 0) {
            return &doc->entries[e];
        }
    }
    return NULL;
}

/// A table `name` would collide with a key of the same name in its parent table.
static hf_port_status_t check_key_collision(parser_t *p, const char *name)
{
    const char *dot = strrchr(name, '.');
    char parent[NAME_MAX_LEN];
    const char *last = name;
    if (dot != NULL) {
        size_t plen = (size_t)(dot - name);
        memcpy(parent, name, plen);
        parent[plen] = '\0';
        last = dot + 1;
    } else {
        parent[0] = '\0';
    }
    int32_t pt = find_table_any(p->doc, parent);
    if (pt >= 0) {
        const hf_toml_entry_t *e = find_entry(p->doc, pt, last);
        if (e != NULL) {
            return FAIL(p, "table [%s] collides with key '%s' defined at line %u", name, last,
                        (unsigned)e->line);
        }
    }
    return HF_PORT_OK;
}

static hf_port_status_t new_table(parser_t *p, const char *name, uint32_t line, int32_t aot_index,
                                  bool implicit, int32_t *out)
{
    hf_toml_doc_t *doc = p->doc;
    if (doc->n_tables >= HF_TOML_MAX_TABLES) {
        return fail_at(p, p->line, HF_PORT_E_CAPACITY, "more than %u tables",
                       (unsigned)HF_TOML_MAX_TABLES);
    }
    uint32_t off;
    if (!pool_add(doc, name, strlen(name), &off)) {
        return fail_at(p, p->line, HF_PORT_E_CAPACITY, "string pool of %u bytes exhausted",
                       (unsigned)HF_TOML_STRPOOL_BYTES);
    }
    hf_toml_table_t *t = &doc->tables[doc->n_tables];
    t->name = off;
    t->line = line;
    t->aot_index = aot_index;
    t->implicit = implicit;
    *out = (int32_t)doc->n_tables;
    doc->n_tables++;
    return HF_PORT_OK;
}

static hf_port_status_t parse_header(parser_t *p)
{
    const uint32_t line = p->line;
    bool aot = false;
    char name[NAME_MAX_LEN];
    size_t nlen = 0;
    hf_port_status_t st;

    p->i++; /* '[' */
    if (peek(p, 0) == '[') {
        aot = true;
        p->i++;
    }
    skip_ws(p);
    for (;;) {
        char part[NAME_MAX_LEN];
        size_t plen = 0;
        st = parse_bare_key(p, part, sizeof part, &plen);
        if (st != HF_PORT_OK) {
            return st;
        }
        if (nlen + plen + 2U > sizeof name) {
            return FAIL(p, "table name longer than %u characters", (unsigned)(sizeof name - 1U));
        }
        if (nlen > 0) {
            name[nlen++] = '.';
        }
        memcpy(&name[nlen], part, plen);
        nlen += plen;
        name[nlen] = '\0';
        skip_ws(p);
        if (peek(p, 0) == '.') {
            p->i++;
            skip_ws(p);
            continue;
        }
        break;
    }
    if (peek(p, 0) != ']' || (aot && peek(p, 1) != ']')) {
        return FAIL(p, "expected '%s' to close the table header [%s%s", aot ? "]]" : "]",
                    aot ? "[" : "", name);
    }
    p->i += aot ? 2U : 1U;

    /* Every proper prefix is an (implicit) plain table. */
    for (size_t k = 0; k < nlen; ++k) {
        if (name[k] != '.') {
            continue;
        }
        char prefix[NAME_MAX_LEN];
        memcpy(prefix, name, k);
        prefix[k] = '\0';
        int32_t t = find_table_any(p->doc, prefix);
        if (t >= 0 && p->doc->tables[t].aot_index >= 0) {
            return FAIL(p,
                        "[%s]: sub-tables of array-of-tables elements ([[%s]]) are outside the "
                        "accepted subset",
                        name, prefix);
        }
        if (t < 0) {
            st = check_key_collision(p, prefix);
            if (st != HF_PORT_OK) {
                return st;
            }
            st = new_table(p, prefix, 0, HF_TOML_PLAIN_TABLE, true, &t);
            if (st != HF_PORT_OK) {
                return st;
            }
        }
    }

    int32_t t = find_table_any(p->doc, name);
    if (aot) {
        if (t >= 0 && p->doc->tables[t].aot_index < 0) {
            return FAIL(p, "[[%s]]: '%s' is already a plain table%s", name, name,
                        p->doc->tables[t].implicit ? " (implied by a longer header)" : "");
        }
        int32_t count = 0;
        for (uint32_t k = 0; k < p->doc->n_tables; ++k) {
            if (strcmp(pool_str(p->doc, p->doc->tables[k].name), name) == 0) {
                ++count;
            }
        }
        if (t < 0) {
            st = check_key_collision(p, name);
            if (st != HF_PORT_OK) {
                return st;
            }
        }
        st = new_table(p, name, line, count, false, &p->cur);
        if (st != HF_PORT_OK) {
            return st;
        }
    } else {
        if (t >= 0) {
            hf_toml_table_t *tb = &p->doc->tables[t];
            if (tb->aot_index >= 0) {
                return FAIL(p, "[%s]: '%s' is already an array of tables (line %u)", name, name,
                            (unsigned)tb->line);
            }
            if (!tb->implicit) {
                return FAIL(p, "table [%s] defined twice (first at line %u)", name,
                            (unsigned)tb->line);
            }
            tb->implicit = false;
            tb->line = line;
            p->cur = t;
        } else {
            st = check_key_collision(p, name);
            if (st != HF_PORT_OK) {
                return st;
            }
            st = new_table(p, name, line, HF_TOML_PLAIN_TABLE, false, &p->cur);
            if (st != HF_PORT_OK) {
                return st;
            }
        }
    }
    return end_statement(p);
}

/* ---- values ------------------------------------------------------------------------------- */

static bool is_digit(int c)
{
    return c >= '0' && c <= '9';
}

/// Digits with single underscores between them; appends the digits (no '_') to buf.
static bool scan_digits(const char *tok, size_t *k, char *buf, size_t *b)
{
    if (!is_digit((unsigned char)tok[*k])) {
        return false;
    }
    while (is_digit((unsigned char)tok[*k]) ||
           (tok[*k] == '_' && is_digit((unsigned char)tok[*k + 1U]) && *k > 0)) {
        if (tok[*k] != '_') {
            buf[(*b)++] = tok[*k];
        }
        (*k)++;
    }
    return true;
}

/// Parse a number token at the cursor into e (type, num, i64).
static hf_port_status_t parse_number(parser_t *p, hf_toml_entry_t *e)
{
    char tok[NUM_MAX_LEN] = {0};
    size_t tl = 0;
    while (p->i < p->n) {
        int c = peek(p, 0);
        if (!(is_bare(c) || c == '+' || c == '.' || c == ':')) {
            break;
        }
        if (tl + 1U >= sizeof tok) {
            return FAIL(p, "number literal longer than %u characters", (unsigned)(sizeof tok - 1U));
        }
        tok[tl++] = (char)c;
        p->i++;
    }
    tok[tl] = '\0';
    if (tl == 0) {
        int c = peek(p, 0);
        if (c < 0 || at_eol(p)) {
            return FAIL(p, "missing value");
        }
        if (c >= 0x20 && c < 0x7f) {
            return FAIL(p, "unexpected '%c' where a value was expected", c);
        }
        return FAIL(p, "unexpected byte 0x%02x where a value was expected", (unsigned)c);
    }

    size_t k = 0;
    int sign = 0;
    if (tok[0] == '+' || tok[0] == '-') {
        sign = tok[0] == '-' ? -1 : 1;
        k = 1;
    }
    const char *rest = &tok[k];
    if (strcmp(rest, "inf") == 0 || strcmp(rest, "nan") == 0) {
        e->type = HF_TOML_FLOAT;
        if (rest[0] == 'i') {
            e->num = sign < 0 ? -(double)HUGE_VAL : (double)HUGE_VAL;
        } else {
            e->num = sign < 0 ? -(double)NAN : (double)NAN;
        }
        return HF_PORT_OK;
    }
    if (strchr(tok, ':') != NULL ||
        (tl >= 5 && is_digit((unsigned char)tok[0]) && tok[4] == '-' && sign == 0)) {
        return FAIL(p, "'%s': dates and times are outside the accepted subset", tok);
    }
    if (rest[0] == '0' && (rest[1] == 'x' || rest[1] == 'o' || rest[1] == 'b')) {
        return FAIL(p, "'%s': hexadecimal/octal/binary integers are outside the accepted subset",
                    tok);
    }
    char buf[NUM_MAX_LEN + 4];
    size_t b = 0;
    if (sign < 0) {
        buf[b++] = '-';
    }
    const size_t int_start = k;
    if (!scan_digits(tok, &k, buf, &b)) {
        return FAIL(p, "'%s' is not a value (numbers, \"strings\", true/false, [arrays])", tok);
    }
    if (tok[int_start] == '0' && k - int_start > 1U) {
        return FAIL(p, "'%s': leading zeros are not allowed", tok);
    }
    bool is_float = false;
    if (tok[k] == '.') {
        is_float = true;
        buf[b++] = tok[k++];
        if (!scan_digits(tok, &k, buf, &b)) {
            return FAIL(p, "'%s': a digit must follow the decimal point", tok);
        }
    }
    if (tok[k] == 'e' || tok[k] == 'E') {
        is_float = true;
        buf[b++] = 'e';
        k++;
        if (tok[k] == '+' || tok[k] == '-') {
            buf[b++] = tok[k++];
        }
        if (!scan_digits(tok, &k, buf, &b)) {
            return FAIL(p, "'%s': the exponent needs digits", tok);
        }
    }
    if (tok[k] != '\0') {
        return FAIL(p, "'%s' is not a valid number", tok);
    }
    buf[b] = '\0';
    errno = 0;
    if (is_float) {
        e->type = HF_TOML_FLOAT;
        e->num = strtod(buf, NULL); /* overflow gives +-HUGE_VAL, i.e. inf, as in TOML */
    } else {
        long long v = strtoll(buf, NULL, 10);
        if (errno == ERANGE) {
            return FAIL(p, "'%s': integer outside the 64-bit range", tok);
        }
        e->type = HF_TOML_INT;
        e->i64 = (int64_t)v;
        e->num = (double)v;
    }
    return HF_PORT_OK;
}

static int hexval(int c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    return -1;
}

/// Append one byte to the string being built at the end of the pool.
static bool pool_put(hf_toml_doc_t *doc, size_t *w, char c)
{
    if (*w + 1U >= HF_TOML_STRPOOL_BYTES) {
        return false;
    }
    doc->pool[(*w)++] = c;
    return true;
}

static hf_port_status_t parse_string(parser_t *p, hf_toml_entry_t *e)
{
    hf_toml_doc_t *doc = p->doc;
    const char q = p->s[p->i];
    if (peek(p, 1) == q && peek(p, 2) == q) {
        return FAIL(p, "multi-line strings are outside the accepted subset");
    }
    p->i++;
    size_t w = doc->pool_used;
    for (;;) {
        int c = peek(p, 0);
        if (c < 0 || c == '\n' || c == '\r') {
            return FAIL(p, "unterminated string (strings end on the same line)");
        }
        if (c == q) {
            p->i++;
            break;
        }
        if (is_ctrl(c)) {
            return FAIL(p, "control character 0x%02x in a string (use an escape)", (unsigned)c);
        }
        if (c == '\\' && q == '"') {
            int d = peek(p, 1);
            p->i += 2;
            char out = 0;
            switch (d) {
            case '"':
                out = '"';
                break;
            case '\\':
                out = '\\';
                break;
            case 'b':
                out = '\b';
                break;
            case 't':
                out = '\t';
                break;
            case 'n':
                out = '\n';
                break;
            case 'f':
                out = '\f';
                break;
            case 'r':
                out = '\r';
                break;
            case 'u':
            case 'U': {
                const int nd = d == 'u' ? 4 : 8;
                uint32_t cp = 0;
                for (int j = 0; j < nd; ++j) {
                    int h = hexval(peek(p, 0));
                    if (h < 0) {
                        return FAIL(p, "\\%c escape needs %d hexadecimal digits", d, nd);
                    }
                    cp = cp * 16U + (uint32_t)h;
                    p->i++;
                }
                if (cp > 0x10FFFFU || (cp >= 0xD800U && cp <= 0xDFFFU)) {
                    return FAIL(p, "\\%c escape U+%X is not a Unicode scalar value", d,
                                (unsigned)cp);
                }
                char u[4];
                size_t un;
                if (cp < 0x80U) {
                    u[0] = (char)cp;
                    un = 1;
                } else if (cp < 0x800U) {
                    u[0] = (char)(0xC0U | (cp >> 6));
                    u[1] = (char)(0x80U | (cp & 0x3FU));
                    un = 2;
                } else if (cp < 0x10000U) {
                    u[0] = (char)(0xE0U | (cp >> 12));
                    u[1] = (char)(0x80U | ((cp >> 6) & 0x3FU));
                    u[2] = (char)(0x80U | (cp & 0x3FU));
                    un = 3;
                } else {
                    u[0] = (char)(0xF0U | (cp >> 18));
                    u[1] = (char)(0x80U | ((cp >> 12) & 0x3FU));
                    u[2] = (char)(0x80U | ((cp >> 6) & 0x3FU));
                    u[3] = (char)(0x80U | (cp & 0x3FU));
                    un = 4;
                }
                for (size_t j = 0; j < un; ++j) {
                    if (!pool_put(doc, &w, u[j])) {
                        goto full;
                    }
                }
                continue;
            }
            default:
                if (d >= 0x20 && d < 0x7f) {
                    return FAIL(p, "unknown escape '\\%c' in a string", d);
                }
                return FAIL(p, "unknown escape in a string");
            }
            if (!pool_put(doc, &w, out)) {
                goto full;
            }
            continue;
        }
        if (!pool_put(doc, &w, (char)c)) {
            goto full;
        }
        p->i++;
    }
    doc->pool[w] = '\0';
    e->type = HF_TOML_STRING;
    e->str = doc->pool_used;
    doc->pool_used = (uint32_t)(w + 1U);
    return HF_PORT_OK;
full:
    return fail_at(p, p->line, HF_PORT_E_CAPACITY, "string pool of %u bytes exhausted",
                   (unsigned)HF_TOML_STRPOOL_BYTES);
}

/// Inside an array: skip spaces, line ends and comments.
static hf_port_status_t skip_array_space(parser_t *p)
{
    for (;;) {
        skip_ws(p);
        if (peek(p, 0) == '#') {
            hf_port_status_t st = skip_comment(p);
            if (st != HF_PORT_OK) {
                return st;
            }
        } else if (at_eol(p)) {
            eat_eol(p);
        } else {
            return HF_PORT_OK;
        }
    }
}

static hf_port_status_t parse_array(parser_t *p, hf_toml_entry_t *e)
{
    hf_toml_doc_t *doc = p->doc;
    const uint32_t open_line = p->line;
    p->i++; /* '[' */
    e->type = HF_TOML_ARRAY;
    e->arr_off = doc->n_numbers;
    e->arr_len = 0;
    for (;;) {
        hf_port_status_t st = skip_array_space(p);
        if (st != HF_PORT_OK) {
            return st;
        }
        int c = peek(p, 0);
        if (c == ']') {
            p->i++;
            return HF_PORT_OK;
        }
        if (c < 0) {
            return fail_at(p, open_line, HF_PORT_E_SYNTAX, "array opened here is never closed");
        }
        if (c == '[' || c == '{' || c == '"' || c == '\'' || c == 't' || c == 'f') {
            return FAIL(p, "arrays may hold numbers only (nested arrays, strings, booleans and "
                           "inline tables are outside the accepted subset)");
        }
        hf_toml_entry_t v;
        memset(&v, 0, sizeof v);
        st = parse_number(p, &v);
        if (st != HF_PORT_OK) {
            return st;
        }
        if (doc->n_numbers >= HF_TOML_MAX_ARRAY_NUMBERS) {
            return fail_at(p, p->line, HF_PORT_E_CAPACITY, "more than %u array numbers",
                           (unsigned)HF_TOML_MAX_ARRAY_NUMBERS);
        }
        doc->numbers[doc->n_numbers++] = v.num;
        e->arr_len++;
        st = skip_array_space(p);
        if (st != HF_PORT_OK) {
            return st;
        }
        c = peek(p, 0);
        if (c == ',') {
            p->i++;
        } else if (c != ']') {
            if (c < 0) {
                return fail_at(p, open_line, HF_PORT_E_SYNTAX, "array opened here is never closed");
            }
            return FAIL(p, "expected ',' or ']' in an array");
        }
    }
}

static hf_port_status_t parse_keyval(parser_t *p)
{
    hf_toml_doc_t *doc = p->doc;
    const uint32_t line = p->line;
    char key[NAME_MAX_LEN];
    size_t klen = 0;
    hf_port_status_t st = parse_bare_key(p, key, sizeof key, &klen);
    if (st != HF_PORT_OK) {
        return st;
    }
    skip_ws(p);
    if (peek(p, 0) == '.') {
        return FAIL(p, "dotted keys ('%s.') are outside the accepted subset: use a [table] header",
                    key);
    }
    if (peek(p, 0) != '=') {
        return FAIL(p, "expected '=' after key '%s'", key);
    }
    p->i++;
    skip_ws(p);

    const hf_toml_entry_t *prev = find_entry(doc, p->cur, key);
    if (prev != NULL) {
        return FAIL(p, "duplicate key '%s' (first at line %u)", key, (unsigned)prev->line);
    }
    {
        /* A key may not share its name with a sub-table of the current table. */
        char full[2 * NAME_MAX_LEN];
        const char *tn = pool_str(doc, doc->tables[p->cur].name);
        if (tn[0] != '\0') {
            (void)snprintf(full, sizeof full, "%s.%s", tn, key);
        } else {
            (void)snprintf(full, sizeof full, "%s", key);
        }
        if (find_table_any(doc, full) >= 0) {
            return FAIL(p, "key '%s' collides with table [%s]", key, full);
        }
    }
    if (doc->n_entries >= HF_TOML_MAX_ENTRIES) {
        return fail_at(p, line, HF_PORT_E_CAPACITY, "more than %u keys",
                       (unsigned)HF_TOML_MAX_ENTRIES);
    }
    hf_toml_entry_t e;
    memset(&e, 0, sizeof e);
    e.table = p->cur;
    e.line = line;
    if (!pool_add(doc, key, klen, &e.key)) {
        return fail_at(p, line, HF_PORT_E_CAPACITY, "string pool of %u bytes exhausted",
                       (unsigned)HF_TOML_STRPOOL_BYTES);
    }

    int c = peek(p, 0);
    if (c == '"' || c == '\'') {
        st = parse_string(p, &e);
    } else if (c == '[') {
        st = parse_array(p, &e);
    } else if (c == '{') {
        st = FAIL(p, "inline tables are outside the accepted subset: use a [table] header");
    } else if (c == 't' || c == 'f') {
        const char *word = c == 't' ? "true" : "false";
        size_t wl = strlen(word);
        if (p->i + wl <= p->n && memcmp(&p->s[p->i], word, wl) == 0 && !is_bare(peek(p, wl))) {
            e.type = HF_TOML_BOOL;
            e.b = c == 't';
            p->i += wl;
            st = HF_PORT_OK;
        } else {
            st = parse_number(p, &e); /* reports the token */
        }
    } else {
        st = parse_number(p, &e);
    }
    if (st != HF_PORT_OK) {
        return st;
    }
    doc->entries[doc->n_entries++] = e;
    return end_statement(p);
}

/// Whole-text UTF-8 check (TOML files are UTF-8; tomllib refuses anything else).
static hf_port_status_t check_utf8(parser_t *p)
{
    uint32_t line = 1;
    size_t i = 0;
    if (p->n >= 3 && (unsigned char)p->s[0] == 0xEF && (unsigned char)p->s[1] == 0xBB &&
        (unsigned char)p->s[2] == 0xBF) {
        return fail_at(p, 1, HF_PORT_E_SYNTAX, "byte-order mark at the start of the file");
    }
    while (i < p->n) {
        const unsigned char c = (unsigned char)p->s[i];
        size_t extra;
        uint32_t cp;
        if (c == '\n') {
            ++line;
        }
        if (c < 0x80U) {
            ++i;
            continue;
        } else if ((c & 0xE0U) == 0xC0U) {
            extra = 1;
            cp = c & 0x1FU;
        } else if ((c & 0xF0U) == 0xE0U) {
            extra = 2;
            cp = c & 0x0FU;
        } else if ((c & 0xF8U) == 0xF0U) {
            extra = 3;
            cp = c & 0x07U;
        } else {
            return fail_at(p, line, HF_PORT_E_SYNTAX, "invalid UTF-8 byte 0x%02x", (unsigned)c);
        }
        if (i + extra >= p->n) {
            return fail_at(p, line, HF_PORT_E_SYNTAX, "truncated UTF-8 sequence");
        }
        for (size_t j = 1; j <= extra; ++j) {
            const unsigned char cc = (unsigned char)p->s[i + j];
            if ((cc & 0xC0U) != 0x80U) {
                return fail_at(p, line, HF_PORT_E_SYNTAX, "invalid UTF-8 sequence");
            }
            cp = (cp << 6) | (cc & 0x3FU);
        }
        static const uint32_t min_cp[4] = {0, 0x80U, 0x800U, 0x10000U};
        if (cp < min_cp[extra] || cp > 0x10FFFFU || (cp >= 0xD800U && cp <= 0xDFFFU)) {
            return fail_at(p, line, HF_PORT_E_SYNTAX, "invalid UTF-8 sequence");
        }
        i += extra + 1U;
    }
    return HF_PORT_OK;
}

hf_port_status_t hf_toml_parse(hf_toml_doc_t *doc, const char *text, size_t len,
                               const char *source_name, char *err, size_t err_len)
{
    if (err != NULL && err_len > 0) {
        err[0] = '\0';
    }
    if (doc == NULL || (text == NULL && len > 0)) {
        if (err != NULL && err_len > 0) {
            (void)snprintf(err, err_len, "hf_toml_parse: NULL argument");
        }
        return HF_PORT_E_ARG;
    }
    (void)snprintf(doc->source, sizeof doc->source, "%s",
                   source_name != NULL ? source_name : "<string>");
    doc->n_tables = 0;
    doc->n_entries = 0;
    doc->n_numbers = 0;
    doc->pool_used = 1;
    doc->pool[0] = '\0';
    doc->tables[0].name = 0;
    doc->tables[0].line = 0;
    doc->tables[0].aot_index = HF_TOML_PLAIN_TABLE;
    doc->tables[0].implicit = false;
    doc->n_tables = 1;

    parser_t p;
    p.doc = doc;
    p.s = text;
    p.n = len;
    p.i = 0;
    p.line = 1;
    p.cur = 0;
    p.err = err;
    p.err_len = err_len;

    hf_port_status_t st = check_utf8(&p);
    while (st == HF_PORT_OK && p.i < p.n) {
        skip_ws(&p);
        int c = peek(&p, 0);
        if (c < 0) {
            break;
        }
        if (c == '#' || at_eol(&p)) {
            st = end_statement(&p);
        } else if (c == '[') {
            st = parse_header(&p);
        } else if (is_bare(c) || c == '"' || c == '\'') {
            st = parse_keyval(&p);
        } else if (c == '\r') {
            st = FAIL(&p, "carriage return not followed by a line feed");
        } else if (c >= 0x20 && c < 0x7f) {
            st = FAIL(&p, "unexpected '%c' at the start of a statement", c);
        } else {
            st = FAIL(&p, "unexpected byte 0x%02x at the start of a statement", (unsigned)c);
        }
    }
    return st;
}

hf_port_status_t hf_toml_load(hf_toml_doc_t *doc, const char *path, char *err, size_t err_len)
{
    if (err != NULL && err_len > 0) {
        err[0] = '\0';
    }
    if (doc == NULL || path == NULL) {
        if (err != NULL && err_len > 0) {
            (void)snprintf(err, err_len, "hf_toml_load: NULL argument");
        }
        return HF_PORT_E_ARG;
    }
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        if (err != NULL && err_len > 0) {
            (void)snprintf(err, err_len, "%s: cannot open: %s", path, strerror(errno));
        }
        return HF_PORT_E_IO;
    }
    char *buf = malloc((size_t)HF_TOML_MAX_FILE_BYTES + 1U);
    if (buf == NULL) {
        (void)fclose(f);
        if (err != NULL && err_len > 0) {
            (void)snprintf(err, err_len, "%s: out of memory", path);
        }
        return HF_PORT_E_NOMEM;
    }
    size_t n = fread(buf, 1, (size_t)HF_TOML_MAX_FILE_BYTES + 1U, f);
    const bool bad = ferror(f) != 0;
    (void)fclose(f);
    hf_port_status_t st;
    if (bad) {
        if (err != NULL && err_len > 0) {
            (void)snprintf(err, err_len, "%s: read error (is it a directory?)", path);
        }
        st = HF_PORT_E_IO;
    } else if (n > (size_t)HF_TOML_MAX_FILE_BYTES) {
        if (err != NULL && err_len > 0) {
            (void)snprintf(err, err_len, "%s: larger than %ld bytes", path,
                           (long)HF_TOML_MAX_FILE_BYTES);
        }
        st = HF_PORT_E_CAPACITY;
    } else {
        st = hf_toml_parse(doc, buf, n, path, err, err_len);
    }
    free(buf);
    return st;
}

/* ---- lookups ------------------------------------------------------------------------------ */

static bool valid_table(const hf_toml_doc_t *doc, int32_t t)
{
    return doc != NULL && t >= 0 && (uint32_t)t < doc->n_tables;
}

int32_t hf_toml_table(const hf_toml_doc_t *doc, const char *name)
{
    if (doc == NULL || name == NULL) {
        return HF_TOML_NO_TABLE;
    }
    int32_t t = find_table_any(doc, name);
    if (t < 0 || doc->tables[t].aot_index >= 0) {
        return HF_TOML_NO_TABLE;
    }
    return t;
}

uint32_t hf_toml_aot_len(const hf_toml_doc_t *doc, const char *name)
{
    uint32_t n = 0;
    if (doc == NULL || name == NULL) {
        return 0;
    }
    for (uint32_t t = 0; t < doc->n_tables; ++t) {
        if (doc->tables[t].aot_index >= 0 &&
            strcmp(pool_str(doc, doc->tables[t].name), name) == 0) {
            ++n;
        }
    }
    return n;
}

int32_t hf_toml_aot_at(const hf_toml_doc_t *doc, const char *name, uint32_t k)
{
    if (doc == NULL || name == NULL) {
        return HF_TOML_NO_TABLE;
    }
    for (uint32_t t = 0; t < doc->n_tables; ++t) {
        if (doc->tables[t].aot_index == (int32_t)k &&
            strcmp(pool_str(doc, doc->tables[t].name), name) == 0) {
            return (int32_t)t;
        }
    }
    return HF_TOML_NO_TABLE;
}

uint32_t hf_toml_table_count(const hf_toml_doc_t *doc)
{
    return doc != NULL ? doc->n_tables : 0;
}

const char *hf_toml_table_name(const hf_toml_doc_t *doc, int32_t t)
{
    return valid_table(doc, t) ? pool_str(doc, doc->tables[t].name) : NULL;
}

uint32_t hf_toml_table_line(const hf_toml_doc_t *doc, int32_t t)
{
    return valid_table(doc, t) ? doc->tables[t].line : 0;
}

int32_t hf_toml_table_aot_index(const hf_toml_doc_t *doc, int32_t t)
{
    return valid_table(doc, t) ? doc->tables[t].aot_index : HF_TOML_PLAIN_TABLE;
}

uint32_t hf_toml_key_count(const hf_toml_doc_t *doc, int32_t t)
{
    uint32_t n = 0;
    if (!valid_table(doc, t)) {
        return 0;
    }
    for (uint32_t e = 0; e < doc->n_entries; ++e) {
        if (doc->entries[e].table == t) {
            ++n;
        }
    }
    return n;
}

const char *hf_toml_key_at(const hf_toml_doc_t *doc, int32_t t, uint32_t i, uint32_t *line)
{
    uint32_t n = 0;
    if (!valid_table(doc, t)) {
        return NULL;
    }
    for (uint32_t e = 0; e < doc->n_entries; ++e) {
        if (doc->entries[e].table == t) {
            if (n == i) {
                if (line != NULL) {
                    *line = doc->entries[e].line;
                }
                return pool_str(doc, doc->entries[e].key);
            }
            ++n;
        }
    }
    return NULL;
}

const hf_toml_entry_t *hf_toml_get(const hf_toml_doc_t *doc, int32_t t, const char *key)
{
    if (!valid_table(doc, t) || key == NULL) {
        return NULL;
    }
    return find_entry(doc, t, key);
}

static hf_port_status_t lookup(const hf_toml_doc_t *doc, int32_t t, const char *key,
                               const hf_toml_entry_t **e)
{
    if (!valid_table(doc, t) || key == NULL) {
        return HF_PORT_E_ARG;
    }
    *e = find_entry(doc, t, key);
    return *e != NULL ? HF_PORT_OK : HF_PORT_E_MISSING;
}

hf_port_status_t hf_toml_get_number(const hf_toml_doc_t *doc, int32_t t, const char *key,
                                    double *out)
{
    const hf_toml_entry_t *e = NULL;
    hf_port_status_t st = lookup(doc, t, key, &e);
    if (st != HF_PORT_OK || out == NULL) {
        return out == NULL ? HF_PORT_E_ARG : st;
    }
    if (e->type != HF_TOML_INT && e->type != HF_TOML_FLOAT) {
        return HF_PORT_E_TYPE;
    }
    *out = e->num;
    return HF_PORT_OK;
}

hf_port_status_t hf_toml_get_int(const hf_toml_doc_t *doc, int32_t t, const char *key, int64_t *out)
{
    const hf_toml_entry_t *e = NULL;
    hf_port_status_t st = lookup(doc, t, key, &e);
    if (st != HF_PORT_OK || out == NULL) {
        return out == NULL ? HF_PORT_E_ARG : st;
    }
    if (e->type != HF_TOML_INT) {
        return HF_PORT_E_TYPE;
    }
    *out = e->i64;
    return HF_PORT_OK;
}

hf_port_status_t hf_toml_get_bool(const hf_toml_doc_t *doc, int32_t t, const char *key, bool *out)
{
    const hf_toml_entry_t *e = NULL;
    hf_port_status_t st = lookup(doc, t, key, &e);
    if (st != HF_PORT_OK || out == NULL) {
        return out == NULL ? HF_PORT_E_ARG : st;
    }
    if (e->type != HF_TOML_BOOL) {
        return HF_PORT_E_TYPE;
    }
    *out = e->b;
    return HF_PORT_OK;
}

hf_port_status_t hf_toml_get_string(const hf_toml_doc_t *doc, int32_t t, const char *key,
                                    const char **out)
{
    const hf_toml_entry_t *e = NULL;
    hf_port_status_t st = lookup(doc, t, key, &e);
    if (st != HF_PORT_OK || out == NULL) {
        return out == NULL ? HF_PORT_E_ARG : st;
    }
    if (e->type != HF_TOML_STRING) {
        return HF_PORT_E_TYPE;
    }
    *out = pool_str(doc, e->str);
    return HF_PORT_OK;
}

hf_port_status_t hf_toml_get_array(const hf_toml_doc_t *doc, int32_t t, const char *key,
                                   const double **vals, uint32_t *n)
{
    const hf_toml_entry_t *e = NULL;
    hf_port_status_t st = lookup(doc, t, key, &e);
    if (st != HF_PORT_OK || vals == NULL || n == NULL) {
        return (vals == NULL || n == NULL) ? HF_PORT_E_ARG : st;
    }
    if (e->type != HF_TOML_ARRAY) {
        return HF_PORT_E_TYPE;
    }
    *vals = &doc->numbers[e->arr_off];
    *n = e->arr_len;
    return HF_PORT_OK;
}

uint32_t hf_toml_key_line(const hf_toml_doc_t *doc, int32_t t, const char *key)
{
    const hf_toml_entry_t *e = hf_toml_get(doc, t, key);
    return e != NULL ? e->line : 0;
}

const char *hf_toml_type_str(hf_toml_type_t type)
{
    switch (type) {
    case HF_TOML_INT:
        return "integer";
    case HF_TOML_FLOAT:
        return "float";
    case HF_TOML_BOOL:
        return "boolean";
    case HF_TOML_STRING:
        return "string";
    case HF_TOML_ARRAY:
        return "array";
    }
    return "?";
}
