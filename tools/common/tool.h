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

/* The largest input tool_read_file takes (grids, polyhedra: 1 GiB; meshes: import.h), and the largest
 * of the small kinds (PNG textures, masks, AU tables, sequences, landmarks: 64 MiB). */
#define TOOL_MAX_FILE ((size_t)1 << 30)
#define TOOL_MAX_SMALL_FILE ((size_t)64 << 20)

/* Reads a whole file into a malloc'ed buffer (*len bytes, plus a NUL not counted), at most
 * TOOL_MAX_FILE bytes; a regular file larger than that is refused before it is read, any
 * other file once that much has arrived. Notes the file as an input of this run (see
 * tool_out_open). Prints "NAME: PATH: reason" and returns NULL on failure. */
char *tool_read_file(const char *path, size_t *len);
/* The same with a limit of max bytes. */
char *tool_read_file_max(const char *path, size_t *len, size_t max);

/* Prints "NAME: PATH:LINE: FIELD: message (result text)" for a failed parse. */
void tool_report(const char *path, fsp_result r, const fsp_diag *diag);

/* Prints "NAME: message" to stderr. Every message (tool_report's too) goes out escaped:
 * a byte that could act on a terminal — a C0 or C1 control, DEL, a byte that is not part
 * of well-formed UTF-8 — is written as \xNN, so input files and file names quoted in a
 * message cannot move the cursor, set a title or the like. */
void tool_error(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;

/* s escaped as messages are, for quoting an input's text or a file name on stdout: one of
 * four static buffers, reused in turn (up to 4096 bytes of s). */
const char *tool_esc(const char *s);

/* An output file written to a temporary file in the same folder and renamed over PATH
 * on commit, so a failed run never leaves a half-written file. When PATH is a symbolic
 * link the link's target is replaced (the link stays); a replaced file keeps its mode. */
typedef struct tool_out {
    FILE *f;
    char path[4096];   /* as given */
    char target[4096]; /* what the rename replaces: path, or its links' target */
    char tmp[4096];
    int mode;          /* the replaced file's mode, or -1 for a new file */
    int err;           /* errno of the first failed write */
    int slot;          /* its place among the temporaries a signal removes, or -1 */
} tool_out;

/* Refuses (prints, returns -1) a path that is one of the files this run has read with
 * tool_read_file, or an existing file that is not a regular file. The temporary file is
 * ".NAME.XXXXXX" beside the target, or ".fsp.XXXXXX" when that would be longer than the
 * folder's longest name (pathconf _PC_NAME_MAX): any name the folder takes can be written.
 * Until it is committed or aborted, SIGINT, SIGTERM, SIGHUP, SIGPIPE and SIGQUIT remove it
 * (a handler, installed on the first open, unlinks every registered temporary and
 * re-raises the signal; a signal the program was started ignoring stays ignored). */
int tool_out_open(tool_out *o, const char *path);
/* Closes the temporary file, checking that every byte was written; returns 0, or -1 with
 * the reason printed and the temporary file removed. */
int tool_out_close(tool_out *o);
/* Closes (unless tool_out_close did) and renames; returns 0 on success (prints the reason
 * otherwise). */
int tool_out_commit(tool_out *o);
/* Closes and removes the temporary file. */
void tool_out_abort(tool_out *o);
/* Commits n outputs as one: closes them all, then renames each into place. When a close or
 * a rename fails, every temporary and every output this call has renamed is removed (an
 * older file one of those replaced is gone too), and -1 is returned (printed). A signal
 * during the renames removes the renamed ones as well. */
int tool_out_commit_all(tool_out *const *outs, int n);
/* An fsp_sink_fn writing to a tool_out (user is the tool_out). */
int tool_out_sink(void *user, const char *data, size_t len);
/* The system's reason for the first failed write to o. */
const char *tool_out_error(const tool_out *o);

/* `target` (absolute, normalised) relative to the folder `from` (absolute, normalised). */
void tool_relative_path(const char *target, const char *from, char *out, size_t cap);
/* The absolute, normalised name of path: realpath(3) when it exists, else its folder's
 * realpath and its base name. 0, or -1 when neither resolves. */
int tool_resolve_name(const char *path, char *out, size_t cap);

/* 1 when a and b name the same file: by device and inode when both exist, by their
 * resolved folder and name when neither does. */
int tool_same_file(const char *a, const char *b);
/* Checks before any work that every output (NULL entries skipped) can be written and every
 * input read, and returns the exit code for what is wrong (printed), or 0:
 *  - TOOL_EXIT_USAGE: an output is one of the inputs or another output, exists and is not a
 *    regular file (a folder), lies in a folder that does not exist or cannot be written,
 *    or has a name longer than its folder takes;
 *  - TOOL_EXIT_FAIL: an input does not exist, cannot be read or is a folder. */
int tool_check_files(const char *const *outs, int nout, const char *const *ins, int nin);
/* The checks of one output, and of one input, alone (the same codes). */
int tool_check_output(const char *path);
int tool_check_input(const char *path);

/* A growable buffer in malloc'ed memory, zero-initialised to start. tool_membuf_sink, an
 * fsp_sink_fn whose user is the tool_membuf, appends and keeps a NUL after the data (not
 * counted in len), so text can be read as a string; -1 when memory runs out. */
typedef struct tool_membuf {
    char *data;
    size_t len, cap;
} tool_membuf;
int tool_membuf_sink(void *user, const char *data, size_t len);
void tool_membuf_free(tool_membuf *m);

/* Monotonic time in seconds. */
double tool_now(void);
/* Stage times for benchmarks: when $FACERENDER_TIMES is set (and not empty), prints
 * "time: WHAT  wall MS  cpu MS  thread MS" on stderr, the wall time since the first mark
 * (facerender's main makes it), the process's CPU time (every thread) and the calling
 * thread's, both since the process started. Silent otherwise; safe from any thread. */
void tool_time_mark(const char *what);
int tool_times_on(void);
/* qsort's comparison of doubles, ascending. */
int tool_cmp_double(const void *a, const void *b);
/* The median of v[0..n-1], n >= 1; sorts v. */
double tool_median(double *v, int n);

/* Progress on stderr when it is a terminal and not quiet: a bar redrawn in place by each
 * step; end finishes its line (once: later calls, and steps after it, print nothing). */
typedef struct tool_progress {
    int enabled;
    int total;
    double start;
} tool_progress;
void tool_progress_begin(tool_progress *p, int total, int quiet);
void tool_progress_step(tool_progress *p, int done, const char *what);
void tool_progress_end(tool_progress *p);
/* Clears the bar's line, when one is drawn, so that a message printed next starts on a
 * clean line; the next step draws the bar again. */
void tool_progress_clear(tool_progress *p);

/* Strict number parsing of command-line values: 0 on success. A value is taken as written:
 * a blank before or after the number is refused (as every option value's is, except the
 * AU lists of --au, whose format allows blanks around its commas). */
int tool_parse_int(const char *s, long lo, long hi, long *out);
int tool_parse_real(const char *s, double *out);

#endif
