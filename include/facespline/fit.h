/* include/facespline/fit.h — least-squares fit of the canonical mask to a range grid,
 * B = (CᵀC)⁻¹ CᵀD, fitting x y z and the texture coordinates s t together.
 *
 * The texture coordinates of sample (g, h) of an R x C grid are s = h / (C - 1),
 * t = g / (R - 1): the grid seen as an image, which is how a cylindrical scanner's colour
 * texture is laid out.
 *
 * Two paths give the same answer (to rounding) where both apply:
 *   separable  a complete grid with separable parameters: C = Bu ⊗ Bw, so the normal
 *              equations split into a 13 x 13 and a 16 x 16 system (O(R C) work).
 *   general    per-sample parameters, weights and missing samples: the 208 x 208 normal
 *              matrix is banded (half-bandwidth 3 * 16 + 3 = 51) and solved by banded
 *              Cholesky.
 * Optional parameter correction: each round projects every sample to its closest
 * surface point (Newton on u, w) and refits on the general path. */
#ifndef FACESPLINE_FIT_H
#define FACESPLINE_FIT_H

#include <stddef.h>

#include "facespline/config.h"
#include "facespline/diag.h"
#include "facespline/mask.h"
#include "facespline/param.h"
#include "facespline/scan.h"

#define FSP_FIT_MAX_CORRECTIONS 16

typedef enum fsp_fit_path {
    FSP_FIT_AUTO,      /* separable when it applies, general otherwise (the default) */
    FSP_FIT_SEPARABLE, /* FSP_E_UNSUPPORTED when it does not apply */
    FSP_FIT_GENERAL
} fsp_fit_path;

typedef struct fsp_fit_desc {
    fsp_fit_path path;
    int corrections;         /* rounds of parameter correction, 0..FSP_FIT_MAX_CORRECTIONS */
    const float *weights;    /* one per sample (r * cols + c), >= 0; NULL: all 1 */
    fsp_real rel_tol;        /* Cholesky pivot tolerance; 0: FSP_SOLVE_DEFAULT_TOL */
    int skip_errors;         /* compute no error figures (report.errors and rounds stay 0): for timing */
} fsp_fit_desc;

/* Error figures in the scan's units, over the valid samples (weight > 0). */
typedef struct fsp_fit_errors {
    fsp_real rms, max;                 /* |S(u_i, w_i) - D_i| at the assigned parameters */
    fsp_real rms_closest, max_closest; /* distance to the closest surface point */
} fsp_fit_errors;

typedef struct fsp_fit_report {
    int points;                        /* samples used */
    fsp_fit_path path;                 /* the path taken (the first solve) */
    fsp_fit_errors errors;             /* of the returned mask */
    int corrections;                   /* rounds done */
    /* round[0] is the fit before any correction, round[k] after k corrections. */
    fsp_fit_errors round[FSP_FIT_MAX_CORRECTIONS + 1];
} fsp_fit_report;

/* Scratch bytes fsp_fit_grid needs for a grid of scan->rows x scan->cols. */
size_t fsp_fit_workspace_size(const fsp_scan *scan);

/* Fits the control points (x y z s t) of `mask` to the valid samples of `scan` with the
 * parameters `params` (made for this grid). Trims and texture of `mask` are kept.
 * `work` must hold fsp_fit_workspace_size(scan) bytes, 8-byte aligned. `desc` and
 * `report` may be NULL. Returns FSP_OK; FSP_E_TOO_FEW_POINTS when a knot span holds no
 * data (diag names the span); FSP_E_SINGULAR when a control point is not determined by
 * the data (diag names it); FSP_E_RANGE for bad weights or sizes; FSP_E_UNSUPPORTED for
 * a forced separable path that does not apply. On failure `mask` is left as it was. */
fsp_result fsp_fit_grid(fsp_mask *mask, const fsp_scan *scan, const fsp_params *params,
                        const fsp_fit_desc *desc, void *work, size_t work_size,
                        fsp_fit_report *report, fsp_diag *diag);

/* The error figures of any mask against the valid samples of a scan, with the samples'
 * assigned parameters `params` as the starting points of the closest-point search. */
void fsp_fit_errors_compute(fsp_fit_errors *errors, const fsp_mask *mask, const fsp_scan *scan,
                            const fsp_params *params, int skip_closest);

/* The closest point of the mask's surface (x y z) to `p`, by damped Newton on (u, w)
 * from (*u, *w), kept in the domain; updates (*u, *w) and returns the distance. */
fsp_real fsp_fit_project(const fsp_mask *mask, const fsp_real p[3], fsp_real *u, fsp_real *w);

#endif
