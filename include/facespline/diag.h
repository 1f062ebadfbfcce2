/* include/facespline/diag.h — result codes and diagnostics.
 *
 * Every function that can fail on data returns an fsp_result. Parsers and solvers also
 * fill an optional fsp_diag (it may be NULL) that says where and why, so a tool can print
 * "face.fsg:12: xyz: expected 3 coordinates, got 2". The library itself never prints. */
#ifndef FACESPLINE_DIAG_H
#define FACESPLINE_DIAG_H

#include <stddef.h>

/* The one table of result codes; new codes are added here only. */
#define FSP_RESULTS(X) \
    X(FSP_OK, "ok") \
    X(FSP_E_SYNTAX, "syntax error") \
    X(FSP_E_RANGE, "value out of range") \
    X(FSP_E_MAGIC, "wrong magic: not a file of the expected kind") \
    X(FSP_E_VERSION, "unsupported format version") \
    X(FSP_E_TRUNCATED, "input ends early") \
    X(FSP_E_DUPLICATE, "duplicate definition") \
    X(FSP_E_MISSING, "a required entry is missing") \
    X(FSP_E_NOT_FINITE, "a number is NaN or infinite") \
    X(FSP_E_TOO_LARGE, "a count or size exceeds the supported maximum") \
    X(FSP_E_UNSUPPORTED, "unsupported feature") \
    X(FSP_E_BUFFER, "a caller buffer is too small") \
    X(FSP_E_SINGULAR, "the system is singular or ill-conditioned") \
    X(FSP_E_TOO_FEW_POINTS, "too few data points decide the fit") \
    X(FSP_E_NOT_CONVERGED, "an iteration did not converge") \
    X(FSP_E_LANDMARKS, "the characteristic points are inconsistent") \
    X(FSP_E_NOT_CLOSED, "the polyhedron is not closed") \
    X(FSP_E_NOT_CONVEX, "the polyhedron is not convex") \
    X(FSP_E_ORIENTATION, "a facet plane points inward") \
    X(FSP_E_DEGENERATE, "degenerate geometry") \
    X(FSP_E_UNKNOWN_NAME, "unknown name") \
    X(FSP_E_ORDER, "entries are out of order") \
    X(FSP_E_IO, "the output sink failed") \
    X(FSP_E_NOMEM, "out of memory")

#define FSP_RESULT_ENUM_(name, text) name,
typedef enum fsp_result { FSP_RESULTS(FSP_RESULT_ENUM_) FSP_RESULT_COUNT } fsp_result;
#undef FSP_RESULT_ENUM_

/* Where and why a call failed. `line` and `column` are 1-based (0: not applicable);
 * `field` names the entry (a keyword, "cp", "pivot", ...); `message` is one sentence.
 * `index` is the number of the item the failure is about, so that a caller need not parse
 * `field` or `message` for it, or -1 when the failure names none. Which item, by field:
 *   field "sample", "xyz", "rgb", "weight", "params": the grid sample, row * cols + col
 *   field "cp": the control point, row * FSP_MASK_COLS + col
 *   field "cp row", "cp column": the row, the column
 *   field "u span", "w span", "knot", "pivot": the knot span, the knot, the pivot
 *   field "face", "colour" of a PLY file: the face, the vertex (0-based)
 *   field a landmark name: its fsp_feature
 *   field "facet N" (fsp_clip_build): the facet N
 *   field "facet N" of fsp_clip_build: the facet N
 * (all 0-based). */
typedef struct fsp_diag {
    int line;
    int column;
    int index;
    char field[48];
    char message[160];
} fsp_diag;

/* The fixed English text of a result code; never NULL ("unknown result" for bad values). */
const char *fsp_result_string(fsp_result result);

/* The enumerator's own name ("FSP_E_SYNTAX"); never NULL. */
const char *fsp_result_name(fsp_result result);

/* Output sink for writers: called with consecutive pieces of the output. Returns 0 on
 * success; any other value stops the writer, which then returns FSP_E_IO. */
typedef int (*fsp_sink_fn)(void *user, const char *data, size_t len);

#endif
