/* include/facespline/scan.h — the range grid: what a Cyberware scanner gives, or the
 * virtual scanner makes. Up to FSP_SCAN_MAX_ROWS x FSP_SCAN_MAX_COLS samples, each an
 * x y z point, an optional colour and a valid flag. Row 0 is at the top of the head,
 * column 0 on the subject's right, so a front view shows the grid as an image.
 * Sample (r, c) is at index r * cols + c.
 *
 * The struct is small; its samples live in caller memory sized by the grid:
 * fsp_scan_bytes(R, C) bytes (R x C x 37 bytes and a little for alignment, so a
 * 512 x 512 full head takes about 9.7 MB and a 49 x 45 face 80 kB). fsp_scan_init hands
 * that memory to the scan; the library never allocates. The scan keeps pointers into
 * the memory, so it must outlive the scan, and copying the struct copies the pointers,
 * not the samples (fsp_scan_copy copies the samples). */
#ifndef FACESPLINE_SCAN_H
#define FACESPLINE_SCAN_H

#include <stddef.h>

#include "facespline/config.h"
#include "facespline/diag.h"

typedef struct fsp_scan {
    int rows, cols;
    int has_color;       /* rgb holds colours (0..1) */
    int has_cylinder;    /* cylinder holds y0, dy, theta0, dtheta (metadata only) */
    fsp_real cylinder[4];
    fsp_real (*xyz)[3];     /* capacity points, in caller memory */
    float (*rgb)[3];        /* capacity colours */
    unsigned char *valid;   /* capacity flags */
    int capacity;           /* samples the memory holds; rows * cols <= capacity */
} fsp_scan;

/* The bytes of caller memory a rows x cols grid needs (any alignment will do: the scan
 * aligns inside it). 0 unless 1 <= rows <= FSP_SCAN_MAX_ROWS and
 * 1 <= cols <= FSP_SCAN_MAX_COLS. */
size_t fsp_scan_bytes(int rows, int cols);

/* An empty grid of rows x cols samples in mem[0..mem_size), all missing, no colour, no
 * cylinder; its capacity is rows x cols samples. FSP_E_RANGE unless
 * 1 <= rows <= FSP_SCAN_MAX_ROWS and 1 <= cols <= FSP_SCAN_MAX_COLS; FSP_E_BUFFER when
 * mem is NULL or mem_size < fsp_scan_bytes(rows, cols). On failure `scan` is untouched. */
fsp_result fsp_scan_init(fsp_scan *scan, int rows, int cols, void *mem, size_t mem_size);

/* Empties an initialised scan and gives it rows x cols samples within its capacity, as
 * fsp_scan_init does (the memory stays). FSP_E_RANGE for sizes below 1,
 * FSP_E_BUFFER when rows x cols exceeds the capacity; then `scan` is untouched. */
fsp_result fsp_scan_reset(fsp_scan *scan, int rows, int cols);

/* Copies the samples, size, colour flag and cylinder of `src` into `dst`, which keeps
 * its own memory. FSP_E_BUFFER when src's rows x cols exceeds dst's capacity. */
fsp_result fsp_scan_copy(fsp_scan *dst, const fsp_scan *src);

/* The size line of a `facespline-grid 1` file in buf[0..len), so a caller can size the
 * memory before fsp_scan_read: FSP_OK with *rows, *cols, or the code and diag that
 * fsp_scan_read gives for a bad header. Only the header is read. */
fsp_result fsp_scan_read_size(int *rows, int *cols, const char *buf, size_t len,
                              fsp_diag *diag);

/* Reads a `facespline-grid 1` file from buf[0..len) (need not be NUL-terminated) into
 * an initialised scan, whose capacity must hold the file's rows x cols (FSP_E_BUFFER,
 * diag field "size", otherwise). Returns FSP_OK, or a code with diag naming the line and
 * field; on failure `scan` is left as it was (the input is validated in full before
 * anything is stored). */
fsp_result fsp_scan_read(fsp_scan *scan, const char *buf, size_t len, fsp_diag *diag);

/* Writes `scan` as `facespline-grid 1`; colours only when has_color. Returns FSP_OK or
 * FSP_E_IO when the sink fails. */
fsp_result fsp_scan_write(const fsp_scan *scan, fsp_sink_fn sink, void *user);

/* The number of valid samples. */
int fsp_scan_count_valid(const fsp_scan *scan);

/* The most points of a rim (fsp_scan_cut_cavity), and how far off the grid its rows and
 * columns may lie. */
#define FSP_CAVITY_RIM_MAX 64
#define FSP_CAVITY_RIM_SPAN 1e6

/* Leaves out of `scan` the samples seen through an opening of the surface (an open mouth:
 * the teeth, the tongue, the inside of the head behind the lips), which are not skin of
 * the surface round the opening. `rim` holds n points (row, col, x, y, z): a closed
 * polygon on the grid (the lips' outline) and the surface point of each, in the scan's
 * units. A valid sample is a cavity sample when its (row, col) lies inside the polygon
 * (even-odd rule along the sample's column) and it lies more than `behind` units behind
 * the rim: its depth along `dir` (out of the surface, towards the viewer; any length but
 * zero) is below the rim's depth there minus `behind`, the rim's depth there being that
 * of the deeper of the rim's two crossings of the sample's column nearest above and
 * below it (each linear along its edge of the rim). A sample at the rim's own depth, such
 * as a closed mouth's lips, is kept whatever the polygon. Each cavity sample's valid flag
 * is cleared; *dropped (may be NULL) gets their number. FSP_E_RANGE, with `scan` and
 * *dropped untouched, for n outside 3 .. FSP_CAVITY_RIM_MAX, a rim value or dir not
 * finite, a rim row or column beyond +-FSP_CAVITY_RIM_SPAN, a zero dir, or `behind`
 * negative or not finite. */
fsp_result fsp_scan_cut_cavity(fsp_scan *scan, int *dropped, const fsp_real (*rim)[5], int n,
                               const fsp_real dir[3], fsp_real behind);

/* The sizes the head scanner and the characteristic-point detectors measure: points whose
 * span (fsp_points_span) lies outside FSP_SPAN_MIN .. FSP_SPAN_MAX units are refused, for
 * beyond them the squares of lengths leave the doubles' range. */
#define FSP_SPAN_MIN 1e-100
#define FSP_SPAN_MAX 1e100

/* The span of the points xyz[0 .. n-1] whose valid[i] is nonzero (valid NULL: all of
 * them): their rms distance from their centroid, in their units, computed without
 * overflow or underflow for coordinates of magnitude below 1e300. 0 when there is no such
 * point or all coincide; NaN when a coordinate is not finite. */
fsp_real fsp_points_span(const fsp_real (*xyz)[3], const unsigned char *valid, long n);

/* The point of the scan at fractional grid coordinates (row, col): the bilinear
 * interpolation of the valid samples among the four around it, their weights
 * renormalised (a missing corner does not pull the point towards the origin). Returns 1,
 * or 0 with p untouched when no valid corner has a positive weight (all four missing,
 * or (row, col) off the grid). */
int fsp_scan_point(const fsp_scan *scan, fsp_real row, fsp_real col, fsp_real p[3]);

#endif
