/* include/facespline/landmark.h — the four characteristic points and the face frame.
 *
 * The paper's characteristic points are the centres of the eyes and the mouth corners.
 * On a range grid they are given as fractional grid coordinates (row, col); on the mask
 * they are the control points (row, col) (5, 6), (5, 9), (8, 6), (8, 9). */
#ifndef FACESPLINE_LANDMARK_H
#define FACESPLINE_LANDMARK_H

#include <stddef.h>

#include "facespline/config.h"
#include "facespline/diag.h"

typedef enum fsp_feature {
    FSP_RIGHT_EYE,   /* the subject's right eye centre: control point (row, col) (5, 6) */
    FSP_LEFT_EYE,    /* (5, 9) */
    FSP_RIGHT_MOUTH, /* the subject's right mouth corner: (8, 6) */
    FSP_LEFT_MOUTH,  /* (8, 9) */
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

#endif
