/// @file hf_core_json.c
#include "hf_core_json.h"

#include <math.h>
#include <stdlib.h>

static void indent(hf_json_t *self)
{
    (void)fputc('\n', self->f);
    for (int i = 0; i < self->depth; ++i) {
        (void)fputs("  ", self->f);
    }
}

/// Separator and indentation before a value or key at the current level.
static void before_item(hf_json_t *self)
{
    if (self->after_key) {
        self->after_key = false;
        return;
    }
    if (self->depth > 0) {
        if (!self->first[self->depth - 1]) {
            (void)fputc(',', self->f);
        }
        self->first[self->depth - 1] = false;
        indent(self);
    }
}

static void open_level(hf_json_t *self, char c)
{
    before_item(self);
    (void)fputc(c, self->f);
    if (self->depth >= HF_JSON_MAX_DEPTH) {
        self->overflow = true;
        return;
    }
    self->first[self->depth] = true;
    self->depth++;
}

static void close_level(hf_json_t *self, char c)
{
    if (self->depth <= 0) {
        self->overflow = true;
        return;
    }
    self->depth--;
    if (!self->first[self->depth]) {
        indent(self);
    }
    (void)fputc(c, self->f);
}

void hf_json_init(hf_json_t *self, FILE *f)
{
    self->f = f;
    self->depth = 0;
    self->after_key = false;
    self->overflow = false;
}

void hf_json_begin_object(hf_json_t *self)
{
    open_level(self, '{');
}

void hf_json_end_object(hf_json_t *self)
{
    close_level(self, '}');
}

void hf_json_begin_array(hf_json_t *self)
{
    open_level(self, '[');
}

void hf_json_end_array(hf_json_t *self)
{
    close_level(self, ']');
}

static void write_escaped(FILE *f, const char *s)
{
    (void)fputc('"', f);
    for (const unsigned char *p = (const unsigned char *)s; *p != '\0'; ++p) {
        if (*p == '"' || *p == '\\') {
            (void)fputc('\\', f);
            (void)fputc(*p, f);
        } else if (*p < 0x20U) {
            (void)fprintf(f, "\\u%04x", (unsigned)*p);
        } else {
            (void)fputc(*p, f);
        }
    }
    (void)fputc('"', f);
}

void hf_json_key(hf_json_t *self, const char *key)
{
    before_item(self);
    write_escaped(self->f, key);
    (void)fputs(": ", self->f);
    self->after_key = true;
}

void hf_json_str(hf_json_t *self, const char *s)
{
    before_item(self);
    write_escaped(self->f, s != NULL ? s : "");
}

static void write_num(FILE *f, double v)
{
    if (!isfinite(v)) {
        (void)fputs("null", f);
    } else if (v == 0.0) {
        (void)fputs("0", f); /* also folds -0 */
    } else {
        /* Shortest of %.15g / %.16g / %.17g that reads back as the same double. */
        char buf[40];
        for (int prec = 15; prec <= 17; ++prec) {
            (void)snprintf(buf, sizeof buf, "%.*g", prec, v);
            if (strtod(buf, NULL) == v) {
                break;
            }
        }
        (void)fputs(buf, f);
    }
}

void hf_json_num(hf_json_t *self, double v)
{
    before_item(self);
    write_num(self->f, v);
}

void hf_json_int(hf_json_t *self, long long v)
{
    before_item(self);
    (void)fprintf(self->f, "%lld", v);
}

void hf_json_bool(hf_json_t *self, bool v)
{
    before_item(self);
    (void)fputs(v ? "true" : "false", self->f);
}

void hf_json_null(hf_json_t *self)
{
    before_item(self);
    (void)fputs("null", self->f);
}

void hf_json_num_array(hf_json_t *self, const double *v, uint32_t n)
{
    before_item(self);
    (void)fputc('[', self->f);
    for (uint32_t i = 0; i < n; ++i) {
        if (i > 0) {
            (void)fputs(", ", self->f);
        }
        write_num(self->f, v[i]);
    }
    (void)fputc(']', self->f);
}

bool hf_json_finish(hf_json_t *self)
{
    (void)fputc('\n', self->f);
    return !self->overflow && self->depth == 0 && fflush(self->f) == 0 && !ferror(self->f);
}
