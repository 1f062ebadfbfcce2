/* include/facespline/facs.h — FACS action units as control-point displacements, expressions
 * as weighted sets of action units, and posing a mask by linear blending. See facespline-au(5).
 *
 * An action unit (AU) moves a few control points of the 13 x 16 mask. Its displacements are
 * stored in the face frame of the mask (fsp_frame: origin the centroid of the four
 * characteristic control points, x from the right eye to the left eye, y the mask's up
 * axis orthogonalised to x, z out of the face, unit the distance between the eyes;
 * fsp_facs_frame), so one table animates every fitted face:
 *
 *     posed(r, c) = neutral(r, c) + sum over AUs a of  weight(a) * frame_to_world(d_a(r, c))
 *
 * with the frame of the *neutral* mask. Intensity 0 leaves the mask bit for bit as it was.
 *
 * AU identifiers are FACS numbers 1..99, optionally followed by `L` or `R` for a unilateral
 * AU on the subject's left (columns 8..15) or right (columns 0..7): "1", "12L", "12R". A
 * table defines either the bilateral AU "12" or its halves "12L" and "12R", never both;
 * where it defines the halves, "12" means 12L + 12R by definition.
 *
 * Everything here works on caller memory: no allocation, no I/O. Parsers take a buffer and
 * its length (no NUL needed) and leave their output untouched on failure. */
#ifndef FACESPLINE_FACS_H
#define FACESPLINE_FACS_H

#include <stddef.h>

#include "facespline/config.h"
#include "facespline/diag.h"
#include "facespline/landmark.h"
#include "facespline/mask.h"

#define FSP_AU_MAX 64          /* action units in a table */
#define FSP_AU_CP_MAX 96       /* control points one AU moves */
#define FSP_EXPR_MAX 64        /* expressions in a table */
#define FSP_EXPR_USE_MAX 32    /* AUs one expression uses */
#define FSP_AU_ID_MAX 8        /* bytes of an AU identifier, NUL included ("12L") */
#define FSP_AU_NUMBER_MAX 99   /* the highest FACS number accepted */

/* Rows of the mask the AU regions are described by (DESIGN.md: the eyes at row 5, the
 * mouth corners at row 8; the nose tip row lies between them). */
#define FSP_FACS_ROW_EYE 5
#define FSP_FACS_ROW_NOSE 7
#define FSP_FACS_ROW_MOUTH 8

typedef struct fsp_au_cp {
    int row, col;
    fsp_real d[3];            /* displacement in face-frame units at intensity 1 */
} fsp_au_cp;

typedef struct fsp_au {
    char id[FSP_AU_ID_MAX];   /* "1", "12L", "12R" */
    char name[FSP_NAME_MAX];  /* a word: "inner_brow_raiser" */
    int ncp;
    fsp_au_cp cp[FSP_AU_CP_MAX];
} fsp_au;

typedef struct fsp_expr_use {
    char id[FSP_AU_ID_MAX];   /* as written: may name a bilateral AU defined by halves */
    fsp_real weight;
} fsp_expr_use;

typedef struct fsp_expr {
    char name[FSP_NAME_MAX];
    int nuse;
    fsp_expr_use use[FSP_EXPR_USE_MAX];
} fsp_expr;

/* A table is about 240 KB: allocate it statically or on the heap, not on a small stack. */
typedef struct fsp_au_table {
    int nau;
    fsp_au au[FSP_AU_MAX];
    int nexpr;
    fsp_expr expr[FSP_EXPR_MAX];
} fsp_au_table;

/* Intensities, one per AU of a table (index as in table->au). */
typedef struct fsp_au_weights {
    fsp_real w[FSP_AU_MAX];
} fsp_au_weights;

/* The largest displacement component, in face-frame units (eye distances), a table may
 * give one control point: an expression moves skin by a fraction of an eye distance (the
 * largest component of the shipped tables is 0.80 in default.fau, 0.61 in the learned
 * ict.fau), and the bound keeps every posed control point, at FSP_AU_MAX_INTENSITY for
 * every AU, finite as a float, which export needs. */
#define FSP_AU_MAX_DISPLACEMENT 100

/* Reads `facespline-au 1`:
 *     au ID NAME             starts an action unit
 *     cp ROW COL DX DY DZ    a displacement of the current AU (face-frame units)
 *     expr NAME              starts an expression
 *     use ID WEIGHT          an AU of the current expression, at WEIGHT
 * Errors (diag names the line and field): FSP_E_MAGIC / FSP_E_VERSION for the first line,
 * FSP_E_SYNTAX (unknown keyword, `cp` before any `au`, a malformed ID, a weight that is
 * not a number, trailing words), FSP_E_NOT_FINITE (NaN, Inf), FSP_E_RANGE (control point
 * outside the mask, a unilateral control point on the wrong side, a displacement component
 * above FSP_AU_MAX_DISPLACEMENT in magnitude), FSP_E_DUPLICATE (an AU,
 * an expression or a control point of one AU given twice; a bilateral AU and one of its
 * halves), FSP_E_TOO_LARGE (more than the FSP_*_MAX entries), FSP_E_UNKNOWN_NAME (`use` of
 * an AU the table does not define). On failure `table` is left as it was. */
fsp_result fsp_au_table_read(fsp_au_table *table, const char *buf, size_t len, fsp_diag *diag);

/* Writes `facespline-au 1`, AUs then expressions, in table order; reals round-trip. */
fsp_result fsp_au_table_write(const fsp_au_table *table, fsp_sink_fn sink, void *user);

/* The built-in default table (the text of data/share/default.fau, compiled in). */
const char *fsp_au_default_text(size_t *len);
/* Reads the built-in table into `table`; FSP_OK always for an unmodified build. */
fsp_result fsp_au_table_default(fsp_au_table *table);

/* The index of the AU whose identifier is exactly `id`, or -1. */
int fsp_au_find(const fsp_au_table *table, const char *id);
/* The index of the expression called `name`, or -1. */
int fsp_expr_find(const fsp_au_table *table, const char *name);

/* Checks an AU identifier: FACS number 1..FSP_AU_NUMBER_MAX without leading zeros,
 * optionally followed by 'L' or 'R'. Returns 0 (bad), 'B' (bilateral), 'L' or 'R'. */
int fsp_au_id_side(const char *id, size_t len);

/* The largest intensity, in magnitude, that an AU may be given: FACS intensities run 0..1,
 * and a few times that is as far as over-driving an AU makes sense; the bound keeps every
 * posed control point and every glTF morph weight (a float) finite. */
#define FSP_AU_MAX_INTENSITY 10

/* All intensities zero. */
void fsp_au_weights_clear(fsp_au_weights *weights);

/* Adds `weight` to the AU `id`: the AU of that identifier, or for a bilateral identifier
 * that the table defines by halves, both halves. FSP_E_UNKNOWN_NAME when neither exists,
 * FSP_E_NOT_FINITE for a weight that is not finite, FSP_E_RANGE for one whose magnitude is
 * above FSP_AU_MAX_INTENSITY; `weights` is unchanged then. */
fsp_result fsp_au_weights_add(fsp_au_weights *weights, const fsp_au_table *table,
                              const char *id, fsp_real weight);

/* Adds `scale` times the expression `name` (FSP_E_UNKNOWN_NAME when absent). */
fsp_result fsp_au_weights_add_expr(fsp_au_weights *weights, const fsp_au_table *table,
                                   const char *name, fsp_real scale);

/* Adds the intensities of a list "ID=W,ID=W" (len bytes; spaces around the commas are
 * allowed; "ID" alone means ID=1). diag->column is the 1-based byte of the bad item.
 * FSP_E_SYNTAX, FSP_E_NOT_FINITE, FSP_E_RANGE (an intensity of magnitude above
 * FSP_AU_MAX_INTENSITY) or FSP_E_UNKNOWN_NAME; `weights` is unchanged then. */
fsp_result fsp_au_weights_parse(fsp_au_weights *weights, const fsp_au_table *table,
                                const char *spec, size_t len, fsp_diag *diag);

/* The Apple ARKit blend-shape name of an AU identifier, or NULL when ARKit has none: the
 * one mapping table of facespline (facespline-au(5) lists it). ARKit's ...Left / ...Right
 * are the subject's left and right, as our L and R:
 *   1 browInnerUp          2L/2R browOuterUpLeft/Right   4L/4R browDownLeft/Right
 *   5L/5R eyeWideLeft/Right 6L/6R cheekSquintLeft/Right  7L/7R eyeSquintLeft/Right
 *   9L/9R noseSneerLeft/Right 10L/10R mouthUpperUpLeft/Right 12L/12R mouthSmileLeft/Right
 *   15L/15R mouthFrownLeft/Right 17 mouthShrugLower 18 mouthPucker 20L/20R
 *   mouthStretchLeft/Right 22 mouthFunnel 24L/24R mouthPressLeft/Right 26 jawOpen
 *   45L/45R eyeBlinkLeft/Right */
const char *fsp_au_arkit_name(const char *id);

/* The face frame of a mask: fsp_frame_from_points_up of its four characteristic control
 * points with the up (0, 1, 0). A mask's coordinates are its grid's, and a grid is upright,
 * y up (the head frame: x to the subject's left, z toward the face; facespline-formats(5)),
 * so y is the grid's up orthogonalised to the eye line: it does not pitch with the face's
 * profile or the fitted mask's eye depth, as the eye-to-mouth line does. A face lying in
 * its grid (its eye-to-mouth line more than FSP_FRAME_UP_FULL from the up, about the eye
 * line) or on its side (the eye line along the up) takes its four points' y instead, from
 * FSP_FRAME_UP_NONE fully. Every caller poses in this frame: au learn's table, pose,
 * animate, export's morph targets and an engine's fsp_facs_pose. FSP_E_DEGENERATE when the
 * points do not span a frame. */
fsp_result fsp_facs_frame(fsp_frame *frame, const fsp_mask *mask);

/* The displacement of every control point (world units, x y z) for `weights`, in the
 * frame of `neutral`: delta[r][c] = sum_a w_a * frame_to_world(d_a(r, c)). AUs of weight
 * exactly 0 contribute nothing. FSP_E_DEGENERATE as fsp_facs_frame; FSP_E_NOT_FINITE when
 * a weight is not finite. `delta` is untouched on failure. */
fsp_result fsp_facs_displacement(fsp_real delta[FSP_MASK_ROWS][FSP_MASK_COLS][3],
                                 const fsp_mask *neutral, const fsp_au_table *table,
                                 const fsp_au_weights *weights);

/* `posed` = `neutral` with every control point moved by fsp_facs_displacement; texture
 * coordinates, trims and texture are copied. `posed` may be `neutral`. A control point no
 * AU of nonzero weight moves keeps its exact bits. On failure `posed` is untouched. */
fsp_result fsp_facs_pose(fsp_mask *posed, const fsp_mask *neutral, const fsp_au_table *table,
                         const fsp_au_weights *weights);

#endif
