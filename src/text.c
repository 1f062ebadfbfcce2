/* src/text.c — the line reader and writer shared by every text format. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "text_int.h"

void fspi_text_init(fspi_text *t, const char *buf, size_t len)
{
    memset(t, 0, sizeof *t);
    t->p = buf;
    t->end = buf + len;
    t->lp = t->lend = t->line_start = buf;
}

static int is_space(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

/* Splits off the next physical line; returns 0 at the end of the input. */
static int raw_line(fspi_text *t)
{
    const char *s, *e, *hash;
    if (t->p >= t->end)
        return 0;
    s = t->p;
    e = memchr(s, '\n', (size_t)(t->end - s));
    if (e) {
        t->p = e + 1;
    } else {
        e = t->end;
        t->p = t->end;
    }
    t->line++;
    hash = memchr(s, '#', (size_t)(e - s));
    if (hash)
        e = hash;
    while (e > s && is_space(e[-1]))
        e--;
    t->line_start = s;
    t->lp = s;
    t->lend = e;
    return 1;
}

int fspi_text_next_line(fspi_text *t)
{
    while (raw_line(t)) {
        while (t->lp < t->lend && is_space(*t->lp))
            t->lp++;
        if (t->lp < t->lend)
            return 1;
    }
    t->lp = t->lend;
    return 0;
}

int fspi_text_line_done(const fspi_text *t)
{
    const char *s = t->lp;
    while (s < t->lend && is_space(*s))
        s++;
    return s >= t->lend;
}

int fspi_text_word(fspi_text *t, const char **w, size_t *n)
{
    const char *s = t->lp, *e;
    size_t k;
    while (s < t->lend && is_space(*s))
        s++;
    if (s >= t->lend) {
        t->lp = s;
        return 0;
    }
    e = s;
    while (e < t->lend && !is_space(*e))
        e++;
    *w = s;
    *n = (size_t)(e - s);
    k = *n < sizeof t->word - 1 ? *n : sizeof t->word - 1;
    memcpy(t->word, s, k);
    t->word[k] = '\0';
    t->lp = e;
    return 1;
}

int fspi_text_accept(fspi_text *t, const char *s)
{
    fspi_text save = *t;
    const char *w;
    size_t n;
    if (fspi_text_word(t, &w, &n) && n == strlen(s) && memcmp(w, s, n) == 0)
        return 1;
    *t = save;
    return 0;
}

static void vfill(fsp_diag *diag, int line, int column, const char *field, const char *fmt,
                  va_list ap)
{
    if (!diag)
        return;
    diag->line = line;
    diag->column = column;
    diag->index = -1;
    snprintf(diag->field, sizeof diag->field, "%s", field ? field : "");
    vsnprintf(diag->message, sizeof diag->message, fmt, ap);
}

fsp_result fspi_text_fail(fspi_text *t, fsp_diag *diag, fsp_result r, const char *field,
                         const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vfill(diag, t->line, (int)(t->lp - t->line_start) + 1, field, fmt, ap);
    va_end(ap);
    return r;
}

fsp_result fspi_diag_fail(fsp_diag *diag, fsp_result r, int line, const char *field,
                         const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vfill(diag, line, 0, field, fmt, ap);
    va_end(ap);
    return r;
}

fsp_result fspi_diag_index(fsp_diag *diag, int index, fsp_result r)
{
    if (diag && r != FSP_OK)
        diag->index = index;
    return r;
}

fsp_result fspi_text_header_versions(fspi_text *t, const char *magic, int lo, int hi,
                                    int *version, fsp_diag *diag)
{
    const char *w, *at;
    size_t n = 0;
    int v;
    fsp_result r;
    if (!raw_line(t))
        return fspi_diag_fail(diag, FSP_E_TRUNCATED, 1, "magic", "empty input, expected '%s %d'",
                             magic, hi);
    if (!fspi_text_word(t, &w, &n) || n != strlen(magic) || memcmp(w, magic, n) != 0)
        return fspi_text_fail(t, diag, FSP_E_MAGIC, "magic", "expected '%s', got '%s'", magic,
                             n ? t->word : "");
    while (t->lp < t->lend && is_space(*t->lp))
        t->lp++;
    at = t->lp; /* so that a wrong version is reported at its column */
    /* Any integer but ours is a version we do not know, however large. */
    r = fspi_text_int(t, INT_MIN, INT_MAX, &v, "version", diag);
    if (r == FSP_E_RANGE)
        return fspi_text_fail(t, diag, FSP_E_VERSION, "version", "version %s is not supported",
                             t->word);
    if (r != FSP_OK)
        return r;
    if (v < lo || v > hi) {
        t->lp = at;
        if (lo == hi)
            return fspi_text_fail(t, diag, FSP_E_VERSION, "version",
                                 "version %d is not supported (this reader knows %d)", v, lo);
        return fspi_text_fail(t, diag, FSP_E_VERSION, "version",
                             "version %d is not supported (this reader knows %d..%d)", v, lo, hi);
    }
    if (version)
        *version = v;
    return fspi_text_line_end(t, "version", diag);
}

fsp_result fspi_text_header(fspi_text *t, const char *magic, int version, fsp_diag *diag)
{
    return fspi_text_header_versions(t, magic, version, version, NULL, diag);
}

fsp_result fspi_text_real(fspi_text *t, fsp_real *v, const char *field, fsp_diag *diag)
{
    const char *w;
    size_t n;
    char tmp[64], *endp;
    double d;
    if (!fspi_text_word(t, &w, &n))
        return fspi_text_fail(t, diag, FSP_E_SYNTAX, field, "expected a number, line ends");
    if (n >= sizeof tmp) {
        t->lp = w;
        return fspi_text_fail(t, diag, FSP_E_SYNTAX, field, "number too long");
    }
    memcpy(tmp, w, n);
    tmp[n] = '\0';
    errno = 0;
    d = strtod(tmp, &endp);
    if (endp != tmp + n || n == 0) {
        t->lp = w;
        return fspi_text_fail(t, diag, FSP_E_SYNTAX, field, "'%s' is not a number",
                             tmp);
    }
    if (!isfinite(d) || (errno == ERANGE && fabs(d) > 1.0)) {
        t->lp = w;
        return fspi_text_fail(t, diag, FSP_E_NOT_FINITE, field, "'%s' is not finite",
                             tmp);
    }
    *v = d;
    return FSP_OK;
}

fsp_result fspi_text_int(fspi_text *t, long lo, long hi, int *v, const char *field, fsp_diag *diag)
{
    const char *w;
    size_t n;
    char tmp[32], *endp;
    long x;
    if (!fspi_text_word(t, &w, &n))
        return fspi_text_fail(t, diag, FSP_E_SYNTAX, field, "expected an integer, line ends");
    if (n >= sizeof tmp) {
        /* Too many digits for any long: out of range; anything else is not an integer. */
        size_t i = (w[0] == '-' || w[0] == '+') ? 1 : 0;
        while (i < n && w[i] >= '0' && w[i] <= '9')
            i++;
        t->lp = w;
        if (i < n)
            return fspi_text_fail(t, diag, FSP_E_SYNTAX, field, "'%s' is not an integer",
                                 t->word);
        return fspi_text_fail(t, diag, FSP_E_RANGE, field, "'%s' is too long",
                             t->word);
    }
    memcpy(tmp, w, n);
    tmp[n] = '\0';
    errno = 0;
    x = strtol(tmp, &endp, 10);
    if (endp != tmp + n) {
        t->lp = w;
        return fspi_text_fail(t, diag, FSP_E_SYNTAX, field, "'%s' is not an integer",
                             tmp);
    }
    if (errno == ERANGE || x < lo || x > hi) {
        t->lp = w;
        return fspi_text_fail(t, diag, FSP_E_RANGE, field, "%s is outside %ld..%ld",
                             tmp, lo, hi);
    }
    *v = (int)x;
    return FSP_OK;
}

fsp_result fspi_text_count(fspi_text *t, long lo, long hi, int *v, const char *field,
                          fsp_diag *diag)
{
    fsp_result r = fspi_text_int(t, lo, hi, v, field, diag);
    /* The integer reader leaves the offending word in t->word; it is all digits here. */
    if (r == FSP_E_RANGE && t->word[0] != '-' && strtod(t->word, NULL) > (double)hi)
        return fspi_text_fail(t, diag, FSP_E_TOO_LARGE, field, "%s exceeds the maximum %ld",
                             t->word, hi);
    return r;
}

fsp_result fspi_text_name(fspi_text *t, char *out, size_t cap, const char *field, fsp_diag *diag)
{
    const char *w;
    size_t n;
    if (!fspi_text_word(t, &w, &n))
        return fspi_text_fail(t, diag, FSP_E_SYNTAX, field, "expected a name, line ends");
    if (n >= cap) {
        t->lp = w;
        return fspi_text_fail(t, diag, FSP_E_TOO_LARGE, field, "name longer than %zu bytes",
                             cap - 1);
    }
    if (memchr(w, '\0', n)) {
        /* A NUL would silently shorten the name (to "" even), which then reads differently. */
        t->lp = w;
        return fspi_text_fail(t, diag, FSP_E_SYNTAX, field, "the name holds a NUL byte");
    }
    memcpy(out, w, n);
    out[n] = '\0';
    return FSP_OK;
}

fsp_result fspi_text_line_end(fspi_text *t, const char *field, fsp_diag *diag)
{
    const char *w;
    size_t n;
    if (fspi_text_word(t, &w, &n)) {
        t->lp = w; /* the column of the unexpected word itself */
        return fspi_text_fail(t, diag, FSP_E_SYNTAX, field, "unexpected '%s' after the entry",
                             t->word);
    }
    return FSP_OK;
}

/* ---- writer ---- */

void fspi_out_init(fspi_out *o, fsp_sink_fn sink, void *user)
{
    o->sink = sink;
    o->user = user;
    o->len = 0;
    o->failed = 0;
}

static void flush(fspi_out *o)
{
    if (o->len && !o->failed && o->sink(o->user, o->buf, o->len) != 0)
        o->failed = 1;
    o->len = 0;
}

void fspi_out_printf(fspi_out *o, const char *fmt, ...)
{
    char tmp[512];
    va_list ap;
    int n;
    va_start(ap, fmt);
    n = vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    if (n < 0 || (size_t)n >= sizeof tmp) {
        o->failed = 1; /* a programming error: no format of ours is that long */
        return;
    }
    if (o->len + (size_t)n > sizeof o->buf)
        flush(o);
    memcpy(o->buf + o->len, tmp, (size_t)n);
    o->len += (size_t)n;
}

void fspi_format_real(char *out, size_t cap, fsp_real v)
{
    snprintf(out, cap, "%.15g", v);
    if (strtod(out, NULL) != v)
        snprintf(out, cap, "%.17g", v);
}

void fspi_out_real(fspi_out *o, fsp_real v)
{
    char tmp[40];
    fspi_format_real(tmp, sizeof tmp, v);
    fspi_out_printf(o, " %s", tmp);
}

fsp_result fspi_out_finish(fspi_out *o)
{
    flush(o);
    return o->failed ? FSP_E_IO : FSP_OK;
}
