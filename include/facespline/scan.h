/* include/facespline/scan.h — the range grid: what a Cyberware scanner gives, or the
 * virtual scanner makes. Up to FSP_SCAN_MAX_ROWS x FSP_SCAN_MAX_COLS samples, each an
 * x y z point, an optional colour and a valid flag. Row 0 is at the top of the head,
 * column 0 on the subject's right, so a front view shows the grid as an image.
 *
 * fsp_scan is large (about 10 MB): allocate it statically or on the heap, not on the
 * stack. Sample (r, c) is at index r * cols + c. */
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
    fsp_real xyz[FSP_SCAN_MAX_SAMPLES][3];
    float rgb[FSP_SCAN_MAX_SAMPLES][3];
    unsigned char valid[FSP_SCAN_MAX_SAMPLES];
} fsp_scan;

/* An empty grid of rows x cols samples, all missing, no colour, no cylinder.
 * FSP_E_RANGE unless 1 <= rows <= FSP_SCAN_MAX_ROWS and 1 <= cols <= FSP_SCAN_MAX_COLS. */
fsp_result fsp_scan_init(fsp_scan *scan, int rows, int cols);

/* Reads a `facespline-grid 1` file from buf[0..len) (need not be NUL-terminated).
 * Returns FSP_OK, or a code with diag naming the line and field; on failure `scan` is
 * left as it was (the input is validated in full before anything is stored). */
fsp_result fsp_scan_read(fsp_scan *scan, const char *buf, size_t len, fsp_diag *diag);

/* Writes `scan` as `facespline-grid 1`; colours only when has_color. Returns FSP_OK or
 * FSP_E_IO when the sink fails. */
fsp_result fsp_scan_write(const fsp_scan *scan, fsp_sink_fn sink, void *user);

/* The number of valid samples. */
int fsp_scan_count_valid(const fsp_scan *scan);

#endif
