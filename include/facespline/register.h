/* include/facespline/register.h — registered parameters: a head's pinned (u, w) corrected so
 * that the same skin lands at the same (u, w) as on a template head.
 *
 * The pinned warp (param.h) fixes (u, w) at the four characteristic points only; between
 * them a brow, a lid or a chin lands wherever the grid's rows and columns put it, and that
 * differs between identities. A template is a head's surface features sampled on a regular
 * (u, w) lattice (FSP_TEMPLATE_NU x FSP_TEMPLATE_NW nodes, FSP_TEMPLATE_STEP apart, over the
 * whole domain [0, 10] x [0, 13]) under its own pinned parameters: each node's position
 * and unit normal in the head's face frame (fsp_frame_from_points_up with the grid's up,
 * the frame fsp_facs_frame poses in: origin, x and unit from the four points, y the grid's
 * up made orthogonal to the eye line). Registration finds a smooth correction field
 * (du, dw)(u, w) — a uniform bicubic B-spline over the parameter domain — such that the
 * head's features at its pinned (u, w) match the template's at (u + du, w + dw), by
 * Gauss–Newton on a coarse-to-fine series of Gaussian-blurred feature images, with a
 * thin-plate smoothness term. The corrected
 * parameters are the pinned ones plus the field:
 *   - the four points keep their Greville values exactly: the field is 0 within
 *     desc.hold knot spans of them (the features and the AU regions round them keep their
 *     pinned parameters, as the fit's parameter correction holds them) and fades in over
 *     as much again;
 *   - du is 0 on the first and last grid rows, dw on the first and last columns, so the
 *     grid still spans the whole domain;
 *   - every grid row and column stays strictly monotone (a field that would fold is scaled
 *     down until it does not), and no sample moves by more than desc.max_shift.
 * The data term is the normal's components along the face frame's x and y (default), less
 * their blur over 2 knot spans: dimensionless, unchanged by the head's size and by its
 * overall slant, and tied to the skin's local shape — the brow ridge, the lids, the nose's
 * sides and base, the lips and the chin crease turn the normal where they are, whatever
 * the head's proportions. */
#ifndef FACESPLINE_REGISTER_H
#define FACESPLINE_REGISTER_H

#include <stddef.h>

#include "facespline/config.h"
#include "facespline/diag.h"
#include "facespline/landmark.h"
#include "facespline/param.h"
#include "facespline/scan.h"

#define FSP_TEMPLATE_NU 51   /* u = 0, 0.2, ..., 10 */
#define FSP_TEMPLATE_NW 66   /* w = 0, 0.2, ..., 13 */
#define FSP_TEMPLATE_STEP 0.2

/* A head's features on the (u, w) lattice. Node (i, j) is at u = i * FSP_TEMPLATE_STEP,
 * w = j * FSP_TEMPLATE_STEP. pos: the surface point in face-frame coordinates (units of
 * the eye distance, axes of fsp_frame); nrm: the unit normal in the frame's axes (z out
 * of the face); valid: nonzero where the head has skin. */
typedef struct fsp_template {
    fsp_real pos[FSP_TEMPLATE_NU][FSP_TEMPLATE_NW][3];
    fsp_real nrm[FSP_TEMPLATE_NU][FSP_TEMPLATE_NW][3];
    unsigned char valid[FSP_TEMPLATE_NU][FSP_TEMPLATE_NW];
} fsp_template;

/* What registration matches. */
typedef enum fsp_register_data {
    FSP_REGISTER_NORMALS,    /* the normal's frame x and y components (default) */
    FSP_REGISTER_POSITIONS,  /* the position's frame x and y, in eye distances */
    FSP_REGISTER_BOTH        /* all four */
} fsp_register_data;

/* Options of fsp_param_register; zero fields mean the defaults. */
typedef struct fsp_register_desc {
    fsp_register_data data;
    int spans_u, spans_w;    /* knot spans of the correction field over [0, 10] x [0, 13];
                              * 0: 10 x 13 (one per knot span), the most */
    fsp_real smooth;         /* weight of the field's second differences; 0: 3e-4 */
    fsp_real max_shift;      /* the largest correction, in knot spans; 0: 1.0 */
    int iterations;          /* Gauss–Newton steps per blur scale; 0: 6 */
    fsp_real hold;           /* the field is 0 within hold knot spans (max norm) of the four
                              * points' Greville values and fades in over as much again;
                              * 0: 0.5 (fit's FSP_FIT_HOLD_DEFAULT); < 0: no fade */
} fsp_register_desc;

typedef struct fsp_register_report {
    int nodes;               /* lattice nodes the last step matched */
    fsp_real cost_before;    /* mean squared feature difference at the pinned parameters */
    fsp_real cost_after;     /* ... at the corrected ones (finest blur scale) */
    fsp_real scale;          /* the factor the field was scaled by (1: as solved) */
    fsp_real max_shift;      /* the largest |(du, dw)| over the grid's samples */
    fsp_real rms_shift;      /* the rms of |(du, dw)| over the valid samples */
} fsp_register_report;

/* The bytes of workspace fsp_template_from_scan and fsp_param_register need for a grid of
 * rows x cols samples; 0 for sizes outside 1..FSP_SCAN_MAX_ROWS, 1..FSP_SCAN_MAX_COLS. */
size_t fsp_register_workspace_size(int rows, int cols);

/* The features of `scan` under `params` (usually pinned by `lm`) on the lattice, in the
 * face frame of the scan's surface at the four points of `lm`. A sample's normal is the
 * cross product of the grid's central differences (one-sided at a gap); each lattice node
 * averages the samples round it (bilinear weights). `work` holds
 * fsp_register_workspace_size(rows, cols) bytes, 8-byte aligned. Returns FSP_OK;
 * FSP_E_BUFFER for a short workspace; FSP_E_RANGE when params are not for this grid;
 * FSP_E_LANDMARKS when a point is off the grid's valid samples; FSP_E_DEGENERATE when the
 * four points span no frame; FSP_E_TOO_FEW_POINTS when fewer than a quarter of the nodes
 * get samples. On failure `tpl` is untouched. */
fsp_result fsp_template_from_scan(fsp_template *tpl, const fsp_scan *scan, const fsp_params *params,
                                  const fsp_landmarks *lm, void *work, size_t work_size,
                                  fsp_diag *diag);

/* Checks a template read from elsewhere: FSP_E_NOT_FINITE for a NaN or infinite value at a
 * valid node, FSP_E_RANGE for a normal of a valid node that is not of unit length (within
 * 1e-3), FSP_E_TOO_FEW_POINTS for fewer than a quarter of the nodes valid; diag's index is
 * the node i * FSP_TEMPLATE_NW + j. */
fsp_result fsp_template_check(const fsp_template *tpl, fsp_diag *diag);

/* Reads `facespline-template 1` from buf[0..len) (facespline-formats(5)): the lattice line
 * (exactly FSP_TEMPLATE_NU FSP_TEMPLATE_NW FSP_TEMPLATE_STEP), then `node I J X Y Z NX NY
 * NZ` lines, each node once, its normal of unit length within 1e-3, at least a quarter of
 * the nodes. Returns FSP_OK or a code with diag naming the line and field (FSP_E_MAGIC,
 * FSP_E_VERSION, FSP_E_SYNTAX, FSP_E_RANGE, FSP_E_NOT_FINITE, FSP_E_DUPLICATE,
 * FSP_E_MISSING, FSP_E_TOO_FEW_POINTS); normals are stored scaled to unit length. On
 * failure `tpl` is untouched. */
fsp_result fsp_template_read(fsp_template *tpl, const char *buf, size_t len, fsp_diag *diag);

/* Writes the valid nodes of `tpl` in that format (nine significant digits). FSP_OK or
 * FSP_E_IO. */
fsp_result fsp_template_write(const fsp_template *tpl, fsp_sink_fn sink, void *user);

/* The registered parameters of `scan`: fsp_param_pinned(params, scan, lm), corrected by
 * registering the scan's features to `tpl` (see the top of this file). kind becomes
 * FSP_PARAM_REGISTERED and separable 0. `work` holds fsp_register_workspace_size(rows,
 * cols) bytes, 8-byte aligned; `report` may be NULL. Returns FSP_OK, or
 * FSP_E_MISSING when tpl is NULL, FSP_E_RANGE for a bad desc field (diag names it),
 * fsp_template_check's codes for a bad template, fsp_param_pinned's and
 * fsp_template_from_scan's codes, FSP_E_SINGULAR when the normal equations are.
 * On failure `params` is untouched. */
fsp_result fsp_param_register(fsp_params *params, const fsp_scan *scan, const fsp_landmarks *lm,
                              const fsp_template *tpl, const fsp_register_desc *desc, void *work,
                              size_t work_size, fsp_register_report *report, fsp_diag *diag);

#endif
