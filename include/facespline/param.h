/* include/facespline/param.h — parameter values (u, w) for every sample of a range grid.
 *
 * All methods span the whole knot domain: grid row 0 gets u = 0 and the last row
 * u = 10; column 0 gets w = 0 and the last column w = 13.
 *   equidistant  u = 10 g / (R - 1), w = 13 h / (C - 1)
 *   chord        chord length along each grid column (for u) and row (for w), averaged
 *                over the grid so the result stays separable (Rogers & Adams)
 *   pinned       a smooth monotone 2-D warp that takes the four characteristic points
 *                to the Greville values of their control points (u = 4, 7; w = 5, 8)
 * Like fsp_scan, fsp_params is a small struct whose values live in caller memory:
 * fsp_params_bytes(R, C) bytes, handed over by fsp_params_init, hold the parameters of
 * any grid of up to R rows and C columns (16 bytes a sample, 4.2 MB at 512 x 512). Every
 * method below returns FSP_E_BUFFER, leaving `params` untouched, when the scan has more
 * rows or columns than that. */
#ifndef FACESPLINE_PARAM_H
#define FACESPLINE_PARAM_H

#include "facespline/config.h"
#include "facespline/diag.h"
#include "facespline/landmark.h"
#include "facespline/scan.h"

typedef enum fsp_param_kind {
    FSP_PARAM_EQUIDISTANT,
    FSP_PARAM_CHORD,
    FSP_PARAM_PINNED,
    FSP_PARAM_REGISTERED                  /* pinned, corrected to a template (register.h) */
} fsp_param_kind;

typedef struct fsp_params {
    int rows, cols;
    fsp_param_kind kind;
    int separable;                        /* u depends on the row only, w on the column only */
    fsp_real *u_row;                      /* valid when separable; max_rows entries */
    fsp_real *w_col;                      /* valid when separable; max_cols entries */
    fsp_real (*uw)[2];                    /* always valid: (u, w) of sample r * cols + c */
    int max_rows, max_cols;               /* the largest grid the memory holds */
} fsp_params;

/* The bytes of caller memory for the parameters of a grid of up to rows x cols samples
 * (any alignment will do). 0 unless 1 <= rows <= FSP_SCAN_MAX_ROWS and
 * 1 <= cols <= FSP_SCAN_MAX_COLS. */
size_t fsp_params_bytes(int rows, int cols);

/* Hands mem[0..mem_size) to `params` for grids of up to rows x cols samples and sets it
 * to an empty (0 x 0) equidistant set. FSP_E_RANGE for sizes outside
 * 1..FSP_SCAN_MAX_ROWS, 1..FSP_SCAN_MAX_COLS; FSP_E_BUFFER when mem is NULL or
 * mem_size < fsp_params_bytes(rows, cols). On failure `params` is untouched. */
fsp_result fsp_params_init(fsp_params *params, int rows, int cols, void *mem, size_t mem_size);

/* "equidistant", "chord", "pinned", "registered"; NULL for other values. */
const char *fsp_param_kind_name(fsp_param_kind kind);
/* FSP_OK and *kind for a known name, FSP_E_UNKNOWN_NAME otherwise. */
fsp_result fsp_param_kind_parse(const char *name, fsp_param_kind *kind);

fsp_result fsp_param_equidistant(fsp_params *params, const fsp_scan *scan);

/* Chord lengths between consecutive valid samples; a column or row with fewer than two
 * valid samples does not vote. FSP_E_DEGENERATE when no row or column votes or the
 * average has a zero step. */
fsp_result fsp_param_chord(fsp_params *params, const fsp_scan *scan);

/* The warp: along every grid column, u is the monotone cubic (Fritsch–Carlson) through
 * (0, 0), (eye row, 4), (mouth row, 7), (R - 1, 10), where the eye and mouth rows at that
 * column blend between the two landmarks with a smoothstep (held beyond them); along
 * every grid row, w likewise through (0, 0), (right column, 5), (left column, 8),
 * (C - 1, 13). Every grid row and column stays strictly monotone. FSP_E_LANDMARKS when
 * fsp_landmarks_check fails. The result is separable only when the eyes and mouth
 * corners are level and aligned. */
fsp_result fsp_param_pinned(fsp_params *params, const fsp_scan *scan, const fsp_landmarks *lm,
                            fsp_diag *diag);

#endif
