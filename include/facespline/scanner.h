/* include/facespline/scanner.h — the virtual cylindrical scanner: a triangle mesh to a
 * range grid, as a Cyberware scanner samples a head.
 *
 * Two ways in:
 *  - fsp_scan_from_mesh scans about the mesh's own vertical (y) axis, as before: for meshes
 *    that come from a cylindrical scanner (Fran), whose axis is the file's y axis.
 *  - The head scanner finds the head's frame (fsp_head_frame_find: the vertical axis
 *    through the head and the direction the face looks, whichever horizontal direction
 *    that is), scans a full turn about it (fsp_scanner_scan with the window of
 *    fsp_scanner_full_window), and cuts a face window from that (by grid cells, by the
 *    characteristic points, clipped to what was scanned) that it scans again at the
 *    resolution asked for. Its grids are in the head frame: x to the subject's left, y up
 *    the axis, z toward the face, the axis at x = z = 0, in the mesh's units.
 *
 * A grid's column c is at angle theta0 + c dtheta about the axis, theta = atan2(x, z) in
 * the head frame (0 in front of the face, negative on the subject's right), row g at
 * height y_top + g dy (dy < 0: row 0 at the top). Each sample is the outermost surface
 * point on its ray from the axis; a ray that meets nothing is invalid (valid = 0). */
#ifndef FACESPLINE_SCANNER_H
#define FACESPLINE_SCANNER_H

#include <stddef.h>

#include "facespline/config.h"
#include "facespline/diag.h"
#include "facespline/landmark.h"
#include "facespline/mesh.h"
#include "facespline/scan.h"

/* ---- scanning about the mesh's own axis ---- */

/* The work limit of every scan: the samples tested against triangles' bounding boxes in
 * one scan may be at most FSP_SCANNER_MAX_OVERDRAW per grid sample plus 4 per triangle
 * (a triangle smaller than the sample spacing tests at most 2 x 2). A scan's cost is
 * then linear in the triangles and the grid, whatever the mesh: a mesh of many large
 * overlapping triangles (copies of one triangle in front of a head) is refused with
 * FSP_E_TOO_LARGE at once instead of being rasterised copy after copy. Real heads stay far
 * below it: the ICT-FaceKit head tests 5.4 samples per sample of its 200 x 200 face grid
 * (teeth, eyes and mouth inside included), Fran's Cyberware scan 2.0. */
#define FSP_SCANNER_MAX_OVERDRAW 64

/* A cylinder around a vertical (y) axis through (axis_x, axis_z) samples the mesh on
 * `rows` heights (row 0 at the top) and `cols` angles (column 0 on the subject's right),
 * keeping the outermost surface hit. */
typedef struct fsp_cylinder_desc {
    int rows, cols;            /* 0: 200 each */
    int axis_auto;             /* find the axis: the least-squares circle centre of the
                                * vertices' (x, z); else the axis is (axis_x, axis_z),
                                * by default the mesh's own y axis, where cylindrical
                                * scanners put theirs */
    fsp_real axis_x, axis_z;
    int range_given;           /* else the vertices' own height and angle ranges about
                                * their mean direction seen from the axis (for a face,
                                * less than a full turn; give the range for a whole head) */
    fsp_real y_top, y_bottom;  /* heights of row 0 and the last row */
    fsp_real theta0, theta1;   /* angles (atan2(x, z) about the axis) of column 0 and the
                                * last column, theta0 < theta1 */
} fsp_cylinder_desc;

/* Fills `scan` (xyz in the mesh's coordinates, valid, the cylinder metadata, and colours
 * when the mesh has them) and, when `st` is not NULL, st[i] with each sample's
 * interpolated texture coordinate (0, 0 for a mesh without them or a missing sample).
 * The radius is interpolated linearly over each triangle in (angle, height): exact at
 * the vertices. Triangles that straddle the angle seam opposite the face are skipped.
 * FSP_E_DEGENERATE when the mesh has no triangle or the axis cannot be found; FSP_E_RANGE
 * for bad sizes; FSP_E_BUFFER when rows x cols exceeds the scan's capacity;
 * FSP_E_TOO_LARGE beyond the work limit (FSP_SCANNER_MAX_OVERDRAW). */
fsp_result fsp_scan_from_mesh(fsp_scan *scan, fsp_real (*st)[2], const fsp_mesh *mesh,
                              const fsp_cylinder_desc *desc, fsp_diag *diag);

/* ---- the head scanner ---- */

/* The head frame, in mesh coordinates: `origin` on the vertical axis (at height 0 along
 * it), and unit vectors x (the subject's left), y (up the axis), z (where the face looks),
 * a right-handed orthonormal basis. */
typedef struct fsp_head_frame {
    fsp_real origin[3];
    fsp_real x[3], y[3], z[3];
} fsp_head_frame;

typedef struct fsp_head_desc {
    fsp_real up[3];       /* the mesh's rough up direction; all 0: +y */
    fsp_real max_roll;    /* radians the head may lean sideways from `up`; 0: 0.35 (20 deg).
                           * Leaning forward or back is kept as the mesh has it. */
    int rows, cols;       /* the coarse full-turn grid of the search; 0: 64 x 240 */
} fsp_head_desc;

/* The bytes of work memory fsp_head_frame_find needs with `desc` (NULL: defaults); 0 for
 * sizes outside 16..FSP_SCAN_MAX_*. */
size_t fsp_head_frame_work_size(const fsp_head_desc *desc);

/* Finds the head frame of `mesh`: the axis is the least-squares circle centre of the
 * vertices seen along `up`; the face direction is the vertical plane about which the
 * coarse full-turn scan is most nearly mirror-symmetric (every half-column of angle
 * tried, then refined), on the side whose profile protrudes (the nose) rather than the
 * smooth back of the head; a sideways lean is found the same way, by the symmetry.
 * FSP_E_DEGENERATE (diag says why) when the mesh has no triangle, no axis, or nothing to
 * be symmetric about; FSP_E_NOT_FINITE for a vertex coordinate of magnitude 1e150 or
 * more (its square would overflow); FSP_E_BUFFER when work_size is too small; FSP_E_RANGE
 * for bad desc values or vertices spanning (fsp_points_span) less than FSP_SPAN_MIN or
 * more than FSP_SPAN_MAX (field "xyz"); FSP_E_TOO_LARGE when its first full-turn scan is beyond the work
 * limit (FSP_SCANNER_MAX_OVERDRAW; a later one that is counts as a failed candidate). On
 * failure `frame` is untouched. */
fsp_result fsp_head_frame_find(fsp_head_frame *frame, const fsp_mesh *mesh,
                               const fsp_head_desc *desc, void *work, size_t work_size,
                               fsp_diag *diag);

/* Moves `frame`'s axis, its directions kept, to the least-squares circle centre (across
 * the frame's y) of the vertices p of `mesh` with y_low <= p . y <= y_high (heights along
 * the frame's y from the mesh's own origin); the new origin is at height 0 along the
 * axis, as fsp_head_frame_find puts it. The caller
 * chooses the band: fsp_head_frame_find fits every vertex, so a bust's shoulders and
 * chest pull the axis away from the head's own; given where the head is (the
 * characteristic points), a band of the head alone gives the head's axis.
 * FSP_E_RANGE unless y_low < y_high; FSP_E_NOT_FINITE for a vertex coordinate of
 * magnitude 1e150 or more; FSP_E_DEGENERATE (diag gives the count) when fewer than 3
 * vertices lie in the band or no circle fits them. On failure `frame` is untouched. */
fsp_result fsp_head_frame_centre(fsp_head_frame *frame, const fsp_mesh *mesh, fsp_real y_low,
                                 fsp_real y_high, fsp_diag *diag);

/* A window of the cylinder about a head frame's axis: rows from height y_top down to
 * y_bottom, columns from angle theta0 to theta1 (radians, theta0 < theta1), both ends
 * sampled. */
typedef struct fsp_scan_window {
    fsp_real y_top, y_bottom;
    fsp_real theta0, theta1;
} fsp_scan_window;

/* The full turn about the axis, over the mesh's height along it: the window of a
 * full cylindrical grid of `cols` columns (theta0 = -pi behind the head, the face at
 * column cols / 2, theta1 = pi - 2 pi / cols). FSP_E_DEGENERATE for a mesh without
 * height; FSP_E_RANGE for cols < 2. */
fsp_result fsp_scanner_full_window(fsp_scan_window *win, const fsp_mesh *mesh,
                                   const fsp_head_frame *frame, int cols);

/* Scans `mesh` in window `win` about `frame`'s axis into a rows x cols grid: xyz in the
 * head frame, the cylinder metadata (y_top, dy, theta0, dtheta), colours when the mesh
 * has them, st as for fsp_scan_from_mesh. FSP_E_RANGE for sizes outside
 * 2..FSP_SCAN_MAX_* or an empty window, FSP_E_BUFFER when the scan's capacity is short,
 * FSP_E_DEGENERATE for a mesh without triangles, FSP_E_TOO_LARGE beyond the work limit
 * (FSP_SCANNER_MAX_OVERDRAW; the scan is then left reset, without samples). */
fsp_result fsp_scanner_scan(fsp_scan *scan, fsp_real (*st)[2], const fsp_mesh *mesh,
                            const fsp_head_frame *frame, const fsp_scan_window *win,
                            int rows, int cols, fsp_diag *diag);

/* The window of grid cells r0..r1, c0..c1 (both ends included) of a rows x cols grid
 * scanned in `grid`. FSP_E_RANGE unless 0 <= r0 < r1 < rows and 0 <= c0 < c1 < cols. */
fsp_result fsp_scan_window_cells(fsp_scan_window *win, const fsp_scan_window *grid, int rows,
                                 int cols, int r0, int r1, int c0, int c1);

/* The face window from the characteristic points `lm` found on `scan` (scanned in
 * `grid`), in the canonical mask's proportions with square parameter cells: a cell is a
 * third of the eye distance (the eyes' 3-D points on the scan; where an eye is a hole,
 * the nearest sample of its row gives the depth), since the eyes lie 3 cells apart
 * (Greville values w = 5, 8 of 13). The window's top is 4 cells above the eyes and its
 * bottom 3 cells below the mouth corners (u = 4 and 7 of 10 are the pinned rows: between
 * them the pinned warp takes whatever eye-to-mouth distance the head has), so the
 * forehead and the chin land on the same rows on every head in the face frame's unit.
 * Where the face's front ends sooner below the mouth — the chin's underside, or a neck
 * cut short: the first row, from a cell below the mouth corners down, where fewer than
 * half of the columns between them hold a sample at least half as far from the axis as
 * the mouth's row does — the window ends on the row above it, so on every head it ends
 * at the chin or above it, never on a neck some heads have and others lack. Its width is 13/3 of the mean of the eye and the mouth-corner spacing, centred on the
 * four points. FSP_E_LANDMARKS when fsp_landmarks_check fails or no sample lies in the
 * eyes' rows. */
fsp_result fsp_scan_window_from_landmarks(fsp_scan_window *win, const fsp_scan *scan,
                                          const fsp_scan_window *grid, const fsp_landmarks *lm,
                                          fsp_diag *diag);

/* Clips `win` to the heights and angles where `scan` (scanned in `grid`) holds valid
 * samples, so a pre-cut scan keeps the part of the window that exists. FSP_E_DEGENERATE
 * (win untouched) when no valid sample lies in the window. */
fsp_result fsp_scan_window_clip(fsp_scan_window *win, const fsp_scan *scan,
                                const fsp_scan_window *grid);

/* The fractional grid coordinates (row, col) of a height and angle in a rows x cols grid
 * scanned in `grid`, and back. */
void fsp_scan_window_to_grid(const fsp_scan_window *grid, int rows, int cols, fsp_real y,
                             fsp_real theta, fsp_real *row, fsp_real *col);
void fsp_scan_window_from_grid(const fsp_scan_window *grid, int rows, int cols, fsp_real row,
                               fsp_real col, fsp_real *y, fsp_real *theta);

#endif
