/* src/text_int.h — private: the line reader and writer every text format shares.
 *
 * Readers work on a caller buffer and a length and never read past it: the buffer need
 * not be NUL-terminated. Lines end in LF or CRLF; '#' starts a comment to the end of the
 * line; blank lines are skipped. Numbers are copied into a small local buffer before
 * strtod, so they cannot run past the end of the input either.
 *
 * Every name here starts fspi_: shared between files of the core, not part of the contract
 * (tests/check_exports.sh lets only public and fspi_ names out of the libraries). */
#ifndef FSP_TEXT_INT_H
#define FSP_TEXT_INT_H

#include <stdarg.h>
#include <stddef.h>

#include "facespline/config.h"
#include "facespline/diag.h"

typedef struct fspi_text {
    const char *p, *end;    /* input not yet split into lines */
    const char *lp, *lend;  /* rest of the current line */
    const char *line_start; /* for column numbers */
    int line;               /* 1-based number of the current line */
    char word[64];          /* the last word, NUL-terminated, for messages */
} fspi_text;

void fspi_text_init(fspi_text *t, const char *buf, size_t len);

/* Advances to the next line with content; returns 0 at the end of the input. */
int fspi_text_next_line(fspi_text *t);

/* Reads the first line and checks it is exactly "MAGIC VERSION". */
fsp_result fspi_text_header(fspi_text *t, const char *magic, int version, fsp_diag *diag);
/* The same for a reader of versions lo..hi; *version (may be NULL) gets the file's. */
fsp_result fspi_text_header_versions(fspi_text *t, const char *magic, int lo, int hi,
                                    int *version, fsp_diag *diag);

/* The next word of the current line into *w / *n; returns 0 when the line has no more. */
int fspi_text_word(fspi_text *t, const char **w, size_t *n);

/* 1 when the next word equals `s` (and consumes it), 0 otherwise (consumes nothing). */
int fspi_text_accept(fspi_text *t, const char *s);

/* 1 when the current line has no more words. */
int fspi_text_line_done(const fspi_text *t);

/* Number readers: on failure they fill `diag` with the line, column and `field`. */
fsp_result fspi_text_real(fspi_text *t, fsp_real *v, const char *field, fsp_diag *diag);
fsp_result fspi_text_int(fspi_text *t, long lo, long hi, int *v, const char *field, fsp_diag *diag);
/* A count: like fspi_text_int, but a value above hi (however many digits) is
 * FSP_E_TOO_LARGE; one below lo stays FSP_E_RANGE. */
fsp_result fspi_text_count(fspi_text *t, long lo, long hi, int *v, const char *field,
                          fsp_diag *diag);
/* A word of at most cap-1 characters, holding no NUL byte, copied into out. */
fsp_result fspi_text_name(fspi_text *t, char *out, size_t cap, const char *field, fsp_diag *diag);

/* FSP_E_SYNTAX when the current line has words left. */
fsp_result fspi_text_line_end(fspi_text *t, const char *field, fsp_diag *diag);

/* Fills diag (when not NULL) for the current line and returns `r`. */
fsp_result fspi_text_fail(fspi_text *t, fsp_diag *diag, fsp_result r, const char *field,
                         const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 5, 6)))
#endif
    ;

/* Fills diag (when not NULL) with no line and returns `r`. */
fsp_result fspi_diag_fail(fsp_diag *diag, fsp_result r, int line, const char *field,
                         const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 5, 6)))
#endif
    ;

/* Sets diag->index (when diag is not NULL and r is a failure) and returns `r`; the fail
 * functions above set it to -1. Use: return fspi_diag_index(diag, i, fspi_diag_fail(...)). */
fsp_result fspi_diag_index(fsp_diag *diag, int index, fsp_result r);


/* Buffered writer over an fsp_sink_fn. Errors are sticky: check fspi_out_finish(). */
typedef struct fspi_out {
    fsp_sink_fn sink;
    void *user;
    size_t len;
    int failed;
    char buf[4096];
} fspi_out;

void fspi_out_init(fspi_out *o, fsp_sink_fn sink, void *user);
void fspi_out_printf(fspi_out *o, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* Writes a real in the shortest of %.15g / %.17g that reads back to the same value,
 * preceded by one space. */
void fspi_out_real(fspi_out *o, fsp_real v);
/* The same text into out (at least 32 bytes), with no leading space. */
void fspi_format_real(char *out, size_t cap, fsp_real v);
fsp_result fspi_out_finish(fspi_out *o);

#endif
