/* tools/features/lmtruth.h — true characteristic points for measuring the detector: the
 * ICT-FaceKit meshes' 68-point landmarks mapped into the grid the scanner makes, Fran's
 * hand-picked points, and errors measured on the scanned surface (what landmarkbench and
 * the tests use). */
#ifndef FSP_LMTRUTH_H
#define FSP_LMTRUTH_H

#include "facespline.h"
#include "import.h"

/* The four points and the nose tip in grid coordinates. */
typedef struct lmtruth {
    fsp_landmarks lm;
    double nose_row, nose_col;
    int has68;             /* p68 holds the 68 points (ICT only) */
    double p68[68][2];     /* row, col of each of the model's 68 landmark vertices */
} lmtruth;

/* Imports MESH (an ICT-FaceKit OBJ) as `facerender import` does with the options `o`
 * (the head scanner: region auto, whole or cells) into a new scan (free() it) and maps its
 * landmarks from JSON (vertex_indices.json, idx_to_landmark_verts, 0-based vertex indices
 * of the 68 points) into the grid, each where the scanner's ray through it lies: eye
 * centre = mean of points 36-41 (the subject's right) and 42-47, mouth corners 48 (right)
 * and 54, nose tip 30; and each of the 68 in p68. NULL after printing why. */
fsp_scan *lmtruth_ict(lmtruth *truth, const char *mesh_path, const char *json_path, const tool_import_opts *o);

/* Fran as the shipped landmarks were picked on: DIR/fran_cut.vtk imported at 49 x 45
 * about her scanner's axis with DIR/fran_cut.png as its colour (`facerender import
 * DIR/fran_cut.vtk --axis 0 0 --texture DIR/fran_cut.png --rows 49 --cols 45`), the
 * truth DIR/fran.fsl (no nose tip: -1). A new scan (free() it), NULL after printing why. */
fsp_scan *lmtruth_fran(lmtruth *truth, const char *dir);

/* Fran through the head scanner with the options `o` (`facerender import
 * DIR/fran_cut.vtk --texture DIR/fran_cut.png` with o's region and size): her hand-picked
 * points, which lie on her own 49 x 45 grid, moved to the valid sample of the new grid
 * nearest in 3-D (within half a sample; the scanner puts the grid in its head frame). A
 * new scan (free() it), NULL after printing why. */
fsp_scan *lmtruth_fran_scanned(lmtruth *truth, const char *dir, const tool_import_opts *o);

/* p (in the mesh's coordinates) in the head frame f, the frame of the head scanner's grids. */
void lmtruth_frame_point(const fsp_head_frame *f, const fsp_real p[3], fsp_real out[3]);

/* The grid position (row, col) of the head scanner's ray through p (mesh coordinates) on
 * a grid of `rows` x `cols` imported with `info` (its frame and window). */
void lmtruth_grid_of(const tool_import_info *info, int rows, int cols, const fsp_real p[3], double *row, double *col);

/* The five true points of head NAME in JSON (the ict-random landmarks_truth.json: its
 * right_eye, left_eye, right_mouth, left_mouth and nose_tip, mesh coordinates) into p, in
 * that order. 0, or -1 after a message naming the file, the head and the field. */
int lmtruth_read_json(double p[5][3], const char *json, const char *name);

/* The truth t from the five points p (mesh coordinates, as lmtruth_read_json gives them)
 * on `scan`, imported with `info`: each where the scanner's ray through it lies (no 68
 * points); in_frame (if not NULL) gets the four in the head frame, off the surface where
 * they lie off it. */
void lmtruth_from_points(lmtruth *t, double in_frame[4][3], const double p[5][3], const fsp_scan *scan,
                         const tool_import_info *info);

/* The points of the scanned surface at t's four points into out (a point with no surface
 * under it is left as it was). The number found, 4 when all are. */
int lmtruth_surface_points(double out[4][3], const fsp_scan *scan, const lmtruth *t);

/* The length of the path on the scanned surface above the straight grid segment from
 * (r0, c0) to (r1, c1), in scan units (chords over missing samples). */
double lmtruth_surface_distance(const fsp_scan *scan, double r0, double c0, double r1, double c1);

/* The 3-D distance between the points of the scanned surface at (r0, c0) and (r1, c1):
 * both points lie on the surface (a true point behind it, as the ICT eye centre, is
 * taken where the scanner's ray through it meets the surface). For points a few
 * millimetres apart on a face it is the distance along the surface to within a few per
 * cent, and unlike the path above it does not count the eyelashes of the ICT meshes
 * (spikes up to 8 mm high round the eye) as distance. */
double lmtruth_point_distance(const fsp_scan *scan, double r0, double c0, double r1, double c1);

/* The 3-D distance between the surface points at the true eye centres. */
double lmtruth_eye_distance(const fsp_scan *scan, const fsp_landmarks *truth);

/* Writes `m` as an OBJ file of triangles (no texture) with each position p moved to
 * s R (p - c) + c, c the vertices' centroid: R turns by yaw degrees about y (towards +x)
 * and then by pitch degrees about x (the face up). The same head in other units and
 * poses, for the detector's tests and landmarkbench. 0, or -1 after a message. */
int lmtruth_write_transformed(const char *path, const fsp_mesh *m, double s, double yaw, double pitch);

#endif
