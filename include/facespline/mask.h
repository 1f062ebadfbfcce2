/* include/facespline/mask.h — the canonical mask: a bicubic B-spline surface of 13 x 16
 * control points with clamped uniform knots, texture coordinates per control point, and
 * trim curves (closed polygons in (u, w) parameter space) that cut out eyes and mouth.
 *
 * Control point (r, c): row r = 0..12 from forehead to chin (parameter u in [0, 10]),
 * column c = 0..15 from the subject's right to the subject's left (w in [0, 13]). Columns
 * c and 15 - c are mirror pairs. Each control point holds x y z s t. */
#ifndef FACESPLINE_MASK_H
#define FACESPLINE_MASK_H

#include <stddef.h>
#include <stdint.h>

#include "facespline/bspline.h"
#include "facespline/config.h"
#include "facespline/diag.h"
#include "facespline/landmark.h"

#define FSP_NAME_MAX 32
#define FSP_TRIM_MAX 8
#define FSP_TRIM_MAX_POINTS 128
#define FSP_PATH_MAX 256

typedef struct fsp_trim {
    char name[FSP_NAME_MAX];
    int n;                                /* 3..FSP_TRIM_MAX_POINTS */
    fsp_real uw[FSP_TRIM_MAX_POINTS][2];  /* (u, w) of each vertex */
} fsp_trim;

/* A refinement overlay (facespline/refine.h has the model): a bicubic B-spline over the
 * base knot spans [u0, u1] x [w0, w1] with knot spacing 2^-level whose control points
 * are offsets in the base surface's local frame. Only the free control points are
 * stored: rows = 2^level (u1 - u0) - 3 by cols = 2^level (w1 - w0) - 3, row-major, at
 * fsp_mask.ocp[first ..]; the three outer rings of the full net are zero by construction. */
typedef struct fsp_overlay {
    char name[FSP_NAME_MAX];
    int level;                            /* 1..FSP_REFINE_MAX_LEVEL */
    int u0, u1, w0, w1;                   /* base knot spans, 0 <= u0 < u1 <= 10, 0 <= w0 < w1 <= 13 */
    int rows, cols;                       /* free control points (>= 1 each) */
    int first;                            /* index of control point (0, 0) in fsp_mask.ocp */
} fsp_overlay;

typedef struct fsp_mask {
    fsp_real cp[FSP_MASK_ROWS][FSP_MASK_COLS][FSP_MASK_DIM];
    int ntrims;
    fsp_trim trims[FSP_TRIM_MAX];
    char texture[FSP_PATH_MAX];           /* relative to the mask file; "" for none */
    int noverlays;                        /* 0: the plain mask */
    fsp_overlay overlays[FSP_REFINE_MAX];
    fsp_real ocp[FSP_REFINE_MAX_CPS][3];  /* overlay offsets (e1, e2, n), see refine.h */
} fsp_mask;

/* The knot vectors of the canonical mask: u 0 0 0 0 1 .. 9 10 10 10 10 (17 values),
 * w 0 0 0 0 1 .. 12 13 13 13 13 (20 values). */
const fsp_real *fsp_mask_knots_u(void);
const fsp_real *fsp_mask_knots_w(void);

/* A surface descriptor over the mask's base control points (all FSP_MASK_DIM values);
 * it does not see the overlays. */
void fsp_mask_surface(const fsp_mask *mask, fsp_surface *surface);

/* Zero control points, no trims, no texture. */
void fsp_mask_init(fsp_mask *mask);

/* Replaces the trims by the canonical holes: one polygon around each eye centre
 * (u, w) = (4, 5) and (4, 8), and one around the mouth between (7, 5) and (7, 8). */
void fsp_mask_default_trims(fsp_mask *mask);

/* Makes `trim` the closed polygon named `name` through the n points `uw` (n >= 3, in
 * order round an outline, in (u, w)): a closed centripetal Catmull-Rom spline (knot
 * spacing the square root of the chord, so uneven spacing gives no cusp or loop within a
 * span), `steps` vertices a span, the points themselves vertices 0, steps, 2 steps, ...;
 * n * steps <= FSP_TRIM_MAX_POINTS. Returns FSP_OK; FSP_E_RANGE when n or steps is out
 * of range or a vertex lies outside the domain [0, 10] x [0, 13] (the mask file's rule);
 * FSP_E_NOT_FINITE for a point that is not finite; FSP_E_DEGENERATE when two consecutive
 * points coincide or the polygon crosses itself (the even-odd rule would leave a hole
 * inside the hole). On failure `trim` is left as it was. */
fsp_result fsp_mask_trim_spline(fsp_trim *trim, const char *name, const fsp_real (*uw)[2], int n,
                                int steps);

/* Removes the trim named `name` (a closed eye's lids, say, where the mask's surface is
 * skin and no hole belongs), the others keeping their order; the freed slot is zeroed.
 * A mask with no trims is valid everywhere a mask is: drawn, tessellated, exported and
 * written without holes. Returns FSP_OK, or FSP_E_UNKNOWN_NAME when the mask has no trim
 * of that name (the mask unchanged). */
fsp_result fsp_mask_trim_remove(fsp_mask *mask, const char *name);

/* Point (x y z s t) and first partials at (u, w) of the refined surface: the base plus
 * the offsets of every overlay (facespline/refine.h; x y z only, s t are the base's).
 * du/dw may be NULL. Without overlays this is the base surface, bit for bit. */
void fsp_mask_eval(const fsp_mask *mask, fsp_real u, fsp_real w, fsp_real point[FSP_MASK_DIM],
                   fsp_real du[FSP_MASK_DIM], fsp_real dw[FSP_MASK_DIM]);

/* The same with second partials (each output may be NULL). */
void fsp_mask_eval2(const fsp_mask *mask, fsp_real u, fsp_real w, fsp_real point[FSP_MASK_DIM],
                    fsp_real du[FSP_MASK_DIM], fsp_real dw[FSP_MASK_DIM],
                    fsp_real duu[FSP_MASK_DIM], fsp_real duw[FSP_MASK_DIM],
                    fsp_real dww[FSP_MASK_DIM]);

/* The index of the trim polygon containing (u, w) (even-odd rule), or -1. */
int fsp_mask_trim_at(const fsp_mask *mask, fsp_real u, fsp_real w);

/* The positions of the four characteristic control points, for the face frame. */
void fsp_mask_feature_points(const fsp_mask *mask, fsp_real p[FSP_FEATURE_COUNT][3]);

/* Reads `facespline-mask 1`. Only the canonical order, size and knots are accepted;
 * every control point must be given exactly once. On failure `mask` is left as it was. */
fsp_result fsp_mask_read(fsp_mask *mask, const char *buf, size_t len, fsp_diag *diag);

/* fsp_mask_read, refusing (FSP_E_RANGE, the line and field "cp x" .. "cp t" or "overlay
 * offset" named) a control point value or overlay offset above `bound` (> 0) in magnitude:
 * FLT_MAX keeps a mask whose tessellation and exports, in 32-bit floats, can be finite. */
fsp_result fsp_mask_read_within(fsp_mask *mask, const char *buf, size_t len, fsp_real bound,
                                fsp_diag *diag);

/* Writes `facespline-mask 1`: knots, 208 cp lines, trims, texture. */
fsp_result fsp_mask_write(const fsp_mask *mask, fsp_sink_fn sink, void *user);

/* Tessellation into triangles: facespline/tess.h. */

#endif
