/* include/facespline/landmark.h — the four characteristic points and the face frame.
 *
 * The paper's characteristic points are the centres of the eyes and the mouth corners.
 * On a range grid they are given as fractional grid coordinates (row, col); on the mask
 * they are the control points (col 6, row 5), (9, 5), (6, 8), (9, 8). */
#ifndef FACESPLINE_LANDMARK_H
#define FACESPLINE_LANDMARK_H

#include <stddef.h>

#include "facespline/config.h"
#include "facespline/diag.h"
#include "facespline/scan.h"

typedef enum fsp_feature {
    FSP_RIGHT_EYE,   /* the subject's right eye centre: control point (6, 5) */
    FSP_LEFT_EYE,    /* (9, 5) */
    FSP_RIGHT_MOUTH, /* the subject's right mouth corner: (6, 8) */
    FSP_LEFT_MOUTH,  /* (9, 8) */
    FSP_FEATURE_COUNT
} fsp_feature;

/* The file names of the features: "right_eye", "left_eye", "right_mouth", "left_mouth". */
const char *fsp_feature_name(fsp_feature f);

/* The control point (row, col) each feature is pinned to. */
void fsp_feature_cp(fsp_feature f, int *row, int *col);

/* Fractional grid coordinates of the four features (row down, col across). */
typedef struct fsp_landmarks {
    fsp_real row[FSP_FEATURE_COUNT];
    fsp_real col[FSP_FEATURE_COUNT];
} fsp_landmarks;

/* Reads `facespline-landmarks 1`: lines `NAME ROW COL`. All four features are required;
 * other names are allowed and ignored; a feature given twice is FSP_E_DUPLICATE.
 * On failure `lm` is left as it was. */
fsp_result fsp_landmarks_read(fsp_landmarks *lm, const char *buf, size_t len, fsp_diag *diag);
fsp_result fsp_landmarks_write(const fsp_landmarks *lm, fsp_sink_fn sink, void *user);

/* Checks the four are a face within a rows x cols grid: inside it, the right eye left of
 * the left eye (smaller column), each mouth corner below its eye, the eyes above the
 * mouth. FSP_E_LANDMARKS (diag names the feature) otherwise. */
fsp_result fsp_landmarks_check(const fsp_landmarks *lm, int rows, int cols, fsp_diag *diag);

/* The face frame: origin the centroid of the four characteristic points; x from the right
 * eye to the left eye; y up (eye midpoint minus mouth midpoint, orthogonalised to x);
 * z = x × y, out of the face; `unit` the distance between the eye centres. */
typedef struct fsp_frame {
    fsp_real origin[3];
    fsp_real x[3], y[3], z[3];
    fsp_real unit;
} fsp_frame;

/* The frame of four points p[FSP_FEATURE_COUNT][3]. FSP_E_DEGENERATE when the eyes
 * coincide or the mouth midpoint lies on the eye line. */
fsp_result fsp_frame_from_points(fsp_frame *frame, const fsp_real p[FSP_FEATURE_COUNT][3]);

/* A displacement given in frame units and axes, as a world vector. */
void fsp_frame_vector_to_world(const fsp_frame *frame, const fsp_real local[3], fsp_real world[3]);
/* A world vector in frame units and axes. */
void fsp_frame_vector_to_local(const fsp_frame *frame, const fsp_real world[3], fsp_real local[3]);

/* Automatic characteristic points (src/landmark_detect.c). */

/* Options of fsp_landmarks_detect; all zero means the defaults. */
typedef struct fsp_landmarks_detect_desc {
    fsp_real unit;   /* metres per scan unit; 0: guessed from the grid's size (a head is
                      * 0.1 to 0.5 m across: metres, centimetres or millimetres) */
    int no_color;    /* nonzero: geometry only, even when the scan has colour */
} fsp_landmarks_detect_desc;

/* What the detector found. lm holds the four characteristic points; the nose tip is the
 * fifth point. xyz[] and confidence[] are indexed by fsp_feature, then
 * FSP_FEATURE_NOSE_TIP; xyz is the point on the scan at (row, col) (bilinear), confidence
 * in [0, 1] says how clearly the feature stood out (about 0.5 and more: clear). */
#define FSP_FEATURE_NOSE_TIP FSP_FEATURE_COUNT
typedef struct fsp_landmarks_found {
    fsp_landmarks lm;
    fsp_real nose_row, nose_col;
    fsp_real xyz[FSP_FEATURE_COUNT + 1][3];
    fsp_real confidence[FSP_FEATURE_COUNT + 1];
    fsp_real spacing[2];  /* the grid's median sample spacing down the rows and across the
                           * columns, in metres (as measured from xyz and the unit) */
} fsp_landmarks_found;

/* Bytes of workspace fsp_landmarks_detect needs for a rows x cols grid (0 when the size is
 * outside 1..FSP_SCAN_MAX_*). */
size_t fsp_landmarks_detect_work_size(int rows, int cols);

/* Finds the nose tip, the eye centres and the mouth corners on an upright face grid (row 0
 * at the top, column 0 on the subject's right; a whole-head cylindrical grid is fine).
 * Every scale is a physical length turned into samples with the grid's own spacing:
 *   nose tip  the strongest convex cap (height above the surface smoothed at 12 mm) that
 *             has two eye sockets above it;
 *   eyes      the deepest concave socket (band-pass 5 to 20 mm) on each side above the
 *             nose, refined to the convex eyeball in the lid opening, and to the dark
 *             pupil where the scan has colour;
 *   mouth     the lip line: the concave crease between the two convex lips below the
 *             nose (and where there is colour, the dark line in the red lips), traced to
 *             each side across gaps; its ends are the corners.
 * `work` must hold fsp_landmarks_detect_work_size(rows, cols) bytes, 8-byte aligned.
 * Returns FSP_OK; FSP_E_BUFFER when work is NULL or too small; FSP_E_RANGE for a grid
 * smaller than 8 x 8 or a negative or non-finite desc->unit; FSP_E_DEGENERATE (diag names
 * the feature) when the grid has no valid sample, no measurable spacing, or no feature
 * stands out (a flat plane); FSP_E_LANDMARKS when the points found are not a face
 * (fsp_landmarks_check). On failure `found` is left as it was. */
fsp_result fsp_landmarks_detect(fsp_landmarks_found *found, const fsp_scan *scan,
                                const fsp_landmarks_detect_desc *desc, void *work,
                                size_t work_size, fsp_diag *diag);

#endif
