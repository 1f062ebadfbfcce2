/* tools/common/tool.h — what every facespline program shares: reading files, writing them
 * atomically, printing diagnostics, timing and progress. The core never does any of this. */
#ifndef FSP_TOOL_H
#define FSP_TOOL_H

#include <stdio.h>

#include "facespline.h"

/* Exit codes of every tool. */
enum { TOOL_EXIT_OK = 0, TOOL_EXIT_FAIL = 1, TOOL_EXIT_USAGE = 2 };

/* The program name for messages ("facerender"). */
extern const char *tool_name;

/* Reads a whole file into a malloc'ed buffer (*len bytes, plus a NUL not counted).
 * Prints "NAME: PATH: reason" and returns NULL on failure. */
char *tool_read_file(const char *path, size_t *len);

/* Prints "NAME: PATH:LINE: FIELD: message (result text)" for a failed parse. */
void tool_report(const char *path, fsp_result r, const fsp_diag *diag);

/* Prints "NAME: message" to stderr. */
void tool_error(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;

/* An output file written to a temporary file in the same folder and renamed over PATH
 * on commit, so a failed run never leaves a half-written file. */
typedef struct tool_out {
    FILE *f;
    char path[4096];
    char tmp[4096];
} tool_out;

int tool_out_open(tool_out *o, const char *path);
/* Closes and renames; returns 0 on success (prints the reason otherwise). */
int tool_out_commit(tool_out *o);
/* Closes and removes the temporary file. */
void tool_out_abort(tool_out *o);
/* An fsp_sink_fn writing to a tool_out (user is the tool_out). */
int tool_out_sink(void *user, const char *data, size_t len);

/* Monotonic time in seconds. */
double tool_now(void);

/* Progress on stderr when it is a terminal and not quiet. */
typedef struct tool_progress {
    int enabled;
    int total;
    double start;
} tool_progress;
void tool_progress_begin(tool_progress *p, int total, int quiet);
void tool_progress_step(tool_progress *p, int done, const char *what);
void tool_progress_end(tool_progress *p);

/* Strict number parsing of command-line values: 0 on success. */
int tool_parse_int(const char *s, long lo, long hi, long *out);
int tool_parse_real(const char *s, double *out);

#endif
