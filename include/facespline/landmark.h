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
#include "facespline/scan.h"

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

/* The least distance, in samples (Euclidean in (row, col)), between any two of the four
 * points: the pinned parameters put three knot spans between the eyes and three between
 * eyes and mouth, and closer points would squeeze each of those spans into less than a
 * sample (four points within 1e-6 samples would make an eye distance of nanometres). */
#define FSP_LANDMARK_MIN_SPACING 3.0

/* Checks the four are a face within a rows x cols grid: inside it, the right eye left of
 * the left eye (smaller column), each mouth corner below its eye, the eyes above the
 * mouth, every two of them at least FSP_LANDMARK_MIN_SPACING samples apart.
 * FSP_E_LANDMARKS (diag names the feature) otherwise. */
fsp_result fsp_landmarks_check(const fsp_landmarks *lm, int rows, int cols, fsp_diag *diag);

/* The face frame: origin the centroid of the four characteristic points; x from the right
 * eye to the left eye; y up, orthogonalised to x (fsp_frame_from_points: the eye midpoint
 * minus the mouth midpoint; fsp_frame_from_points_up, what fsp_facs_frame takes: a given up
 * axis); z = x × y, out of the face; `unit` the distance between the eye centres. */
typedef struct fsp_frame {
    fsp_real origin[3];
    fsp_real x[3], y[3], z[3];
    fsp_real unit;
} fsp_frame;

/* The frame of four points p[FSP_FEATURE_COUNT][3]. FSP_E_DEGENERATE when the eyes
 * coincide or the mouth midpoint lies on the eye line. */
fsp_result fsp_frame_from_points(fsp_frame *frame, const fsp_real p[FSP_FEATURE_COUNT][3]);

/* Where the four points' y turns from the direction `up` to their own (degrees). */
#define FSP_FRAME_UP_FULL 45.0
#define FSP_FRAME_UP_NONE 75.0

/* The frame of four points whose y is the direction `up` (any length) orthogonalised to
 * x instead of the eye-to-mouth line: origin, x and unit as fsp_frame_from_points, z = x × y.
 * The face's profile and a fitted mask's eye depth pitch the four points' y from face to
 * face (by up to 19 degrees between ICT-FaceKit heads), which an upright head's `up` does
 * not do. Where the four points' y is an angle phi beyond FSP_FRAME_UP_FULL from that up (a
 * turn about the eye line: a face lying back or face down in its coordinates) y is the up
 * turned towards it by phi (phi - FULL) / (NONE - FULL), continuously, and from
 * FSP_FRAME_UP_NONE on it is theirs, as it is when `up` lies along the eye line (a head on
 * its side) or is zero or not finite. FSP_E_DEGENERATE as fsp_frame_from_points. */
fsp_result fsp_frame_from_points_up(fsp_frame *frame, const fsp_real p[FSP_FEATURE_COUNT][3],
                                    const fsp_real up[3]);

/* A displacement given in frame units and axes, as a world vector. */
void fsp_frame_vector_to_world(const fsp_frame *frame, const fsp_real local[3], fsp_real world[3]);
/* A world vector in frame units and axes. */
void fsp_frame_vector_to_local(const fsp_frame *frame, const fsp_real world[3], fsp_real local[3]);

/* Automatic characteristic points (src/landmark_detect.c). */

/* Options of fsp_landmarks_detect; all zero means the defaults. */
typedef struct fsp_landmarks_detect_desc {
    fsp_real unit;   /* metres per scan unit; 0: none needed, every length is a fraction of
                      * the head's own size (fsp_landmarks_detect) */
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
                           * columns over all valid neighbours, in the scan's units */
} fsp_landmarks_found;

/* Bytes of workspace fsp_landmarks_detect needs for a rows x cols grid (0 when the size is
 * outside 1..FSP_SCAN_MAX_*). */
size_t fsp_landmarks_detect_work_size(int rows, int cols);

/* Finds the nose tip, the eye centres and the mouth corners on an upright face grid (row 0
 * at the top, column 0 on the subject's right; a face window or a whole-head cylindrical
 * grid, in any unit). No unit is needed: the lengths below are the millimetres of a head
 * whose rows are 70 mm in radius (an adult head is 140 to 160 mm wide and 180 to 200
 * deep), scaled to the head's own rows: the median over the grid's rows of the radius of
 * the circle through each row's samples (least squares), which a bust's shoulders below
 * the head or a face window's part of the turn hardly change, as they change the grid's
 * extent. Where no face is found at that size, sizes sqrt 2 and 2 times smaller and larger
 * are tried; a face whose eyes are more than 1.5 times nearer or further apart than 63 mm
 * at the size tried is none. desc->unit, when given, sets metres per scan unit instead.
 * Scaling a grid's xyz by any factor in 1e-100 .. 1e100 leaves the (row, col) found alone
 * (up to the rounding of the scaled samples). Each physical scale is turned into samples
 * with the grid's own spacing (the median step between valid neighbours near the nose; for
 * the mouth, near the mouth); the grid is first despiked (samples standing more than 2 mm
 * out of their 4 mm neighbourhood's median). Then:
 *   nose tip  the strongest convex cap (its height above the surface smoothed at 12 mm
 *             plus its height at 20 mm; a candidate is a local maximum at 12 mm) with
 *             an inner eye corner on either side above it and a lip line below it, the
 *             points in a face's order and proportions (the mouth 0.35 to 1.8 eye
 *             distances wide, 0.5 to 2.6 below the eyes, the nose tip 0.3 to 1.8 below
 *             them);
 *   eyes      each inner corner is the deepest point at 5 mm within 8 mm of the deepest
 *             point at 12 mm beside the nasal bridge; the centre is the middle of the lid
 *             opening (the lid margins, convex at 5 mm, with the eyeball between them) found
 *             round the point 17 mm outward of it, or that point where no opening is
 *             resolved (closed eyes, samples coarser than 1.8 mm), refined to the dark
 *             pupil where the scan has colour;
 *   mouth     the lip line: of the creases below the nose (height at 5 mm; darker counts
 *             as deeper where there is colour), the one between the two convex lips
 *             (its depth plus the lower of the lips beside it, each the highest bump at
 *             12 mm within 15 mm above and below), traced to both sides, bridging gaps
 *             of up to 6 mm (12 mm where it stays at least half as deep), until it is
 *             less than 1 mm deep; its ends are the corners
 *             (its scales from the spacing measured 30 mm below the nose tip).
 * Confidences: the nose's height at 12 mm over 12 mm, the inner corners' depth over 6 mm,
 * the mouth's the lesser of the lip line's depth over 1.5 mm and its lips' height over
 * 2 mm, each clipped to [0, 1].
 * `work` must hold fsp_landmarks_detect_work_size(rows, cols) bytes, 8-byte aligned.
 * Returns FSP_OK; FSP_E_RANGE for a grid smaller than 8 x 8, a negative or non-finite
 * desc->unit, valid samples spanning (fsp_points_span) less than FSP_SPAN_MIN or more
 * than FSP_SPAN_MAX scan units (diag field "xyz"), or samples so far apart that no size tried puts 6 samples between
 * the eyes (field "spacing"); FSP_E_BUFFER when work is NULL, too small or unaligned;
 * FSP_E_NOT_FINITE for a valid sample that is not finite; FSP_E_DEGENERATE (diag names
 * the field or feature) when the grid has fewer than 16 valid samples, no measurable
 * spacing, no row that curves, or no face (a flat plane). On failure `found` is left as
 * it was. */
fsp_result fsp_landmarks_detect(fsp_landmarks_found *found, const fsp_scan *scan,
                                const fsp_landmarks_detect_desc *desc, void *work,
                                size_t work_size, fsp_diag *diag);

/* Points to refine (fsp_landmarks_refine): each feature's seed (row, col) on the grid,
 * indexed by fsp_feature, then FSP_FEATURE_NOSE_TIP, as a detector on a rendered view put
 * them (a 68-point detector: the eye centre the mean of its lid contour, the mouth corners,
 * the nose tip). */
typedef struct fsp_landmarks_seed {
    fsp_real row[FSP_FEATURE_COUNT + 1], col[FSP_FEATURE_COUNT + 1];
    fsp_real radius;  /* how far a point may move, in eye distances (the seeds' eyes);
                       * 0: FSP_LANDMARKS_SEED_RADIUS; at most 1 */
} fsp_landmarks_seed;

#define FSP_LANDMARKS_SEED_RADIUS 0.15

/* Refines each point near its seed on the surface, with no unit needed: every length is a
 * fraction of the seeds' eye distance (the 3-D distance between the scan's points at the
 * two eye seeds), unless desc->unit gives metres per scan unit. With `rad` the radius:
 *   nose tip  the highest cap (height above the surface smoothed at 12 mm, the lengths
 *             in millimetres of a head whose eyes are 63 mm apart) within rad (a box) of
 *             its seed;
 *   eyes      the centre of the lid opening whose centre lies within rad (a box) of the
 *             seed: the lids' margins stand out of the eyeball, so at 5 mm an open eye
 *             is a convex ring round a flatter or hollow inside; the opening is the
 *             almond 0.4 as high as wide, 22 to 34 mm wide, whose ring (0.85 to 1.25 of
 *             its size) stands highest above its inside (within 0.7; an inside not
 *             scanned, an opening modelled as a hole, counts as 0), at least 0.3 mm;
 *             its centre the centroid of how far each sample inside lies below the
 *             ring. A closed eye has no ring: its seed stays;
 *   mouth     the lip line: the deepest crease down the column between the two mouth
 *             seeds within rad of their mean row, traced to both sides as
 *             fsp_landmarks_detect traces it; its ends are the corners.
 * A point whose refinement lands further than rad from its seed (2 rad for a mouth corner)
 * or finds nothing keeps its seed, with confidence 0; the others' confidences are as
 * fsp_landmarks_detect's (an eye's: its ring's height over 1.2 mm). The scale is the seeds' own, so the same head in any units gives
 * the same (row, col). `work` as for fsp_landmarks_detect (the same size).
 * Returns FSP_OK; FSP_E_RANGE (diag names the field) for a seed outside the grid or not
 * finite, a radius outside [0, 1], eye seeds fewer than 6 samples apart, samples spanning
 * less than 1e-100 or more than 1e100 scan units, or a grid smaller than 8 x 8;
 * FSP_E_LANDMARKS when the seeds are not in a face's order (fsp_landmarks_check);
 * FSP_E_DEGENERATE when both eye seeds fall on one point of the scan; FSP_E_BUFFER,
 * FSP_E_NOT_FINITE as fsp_landmarks_detect. On failure `found` is left as it was. */
fsp_result fsp_landmarks_refine(fsp_landmarks_found *found, const fsp_scan *scan, const fsp_landmarks_seed *seed,
                                const fsp_landmarks_detect_desc *desc, void *work, size_t work_size,
                                fsp_diag *diag);

#endif
