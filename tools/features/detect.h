/* tools/features/detect.h — the characteristic points of a range grid, by either detector:
 *  - dlib: the grid drawn by the project's renderer (an orthographic view, grey Lambert
 *    shading lit from 40 degrees above the view, times the scan's colour where it has
 *    one), dlib's frontal face detector and 68-point shape predictor on the picture, each
 *    point carried back to the surface by the depth buffer; a second view from the
 *    direction the points' mirror plane gives, framed on the face;
 *  - geometric: fsp_landmarks_detect of the core (no trained model).
 * The five points come from the 68 (iBUG 300-W order): eye centre = mean of 36-41 (the
 * subject's right) and 42-47, mouth corners 48 and 54, nose tip 30.
 * Not thread-safe: the renderer and the dlib detector are kept for the process. */
#ifndef FSP_TOOL_DETECT_H
#define FSP_TOOL_DETECT_H

#include "facespline.h"

typedef enum tool_detector {
    TOOL_DETECTOR_AUTO,      /* dlib where it is built and its model is installed */
    TOOL_DETECTOR_DLIB,
    TOOL_DETECTOR_GEOMETRIC
} tool_detector;

/* "auto", "dlib", "geometric". */
const char *tool_detector_name(tool_detector d);
/* 0 with *d set, -1 for another word. */
int tool_detector_parse(const char *s, tool_detector *d);
/* 1 when this build has the dlib detector. */
int tool_detector_have_dlib(void);
/* Two lines for --help: which detectors this build has and what auto means; what
 * --refine-points does. */
const char *tool_detector_help(void);
/* 0 with *which set to the TOOL_REFINE_* of "none", "eyes", "mouth", "nose" or "all" (the
 * words of --refine-points and landmarkbench's --refine), -1 for another word. */
int tool_refine_parse(const char *s, int *which);

/* A dlib detection below this score is refused (dlib's own detection confidence of the
 * final view). */
#define TOOL_DLIB_MIN_SCORE 0.4

/* The pictures of the final view drawn for its points (the view and a companion lit and
 * sized otherwise), and the most searches the final points are the median of (each
 * picture as drawn and left-right mirrored). */
#define TOOL_DLIB_PICTURES 2
#define TOOL_DLIB_VIEWS 4

typedef struct tool_detect_opts {
    tool_detector detector;
    int no_color;            /* geometry only (dlib: grey shading without the colour) */
    fsp_real unit;           /* the geometric detector's metres per unit; 0: none needed,
                              * its lengths from the head's own size (landmark.h) */
    const char *overlay;     /* dlib: write the last view with its 68 points (PNG) here */
    int quick;               /* dlib: the first view that shows a face, and the direction
                              * its points' mirror plane gives (yaw, pitch, view_dir) not
                              * drawn again: for the face's direction alone */
    int one_view;            /* dlib: the final view's points from that view alone, not
                              * the median over it and its companions (other lights and
                              * sizes) */
    int serial;              /* dlib: the final view's companions searched on the calling
                              * thread alone, as where a second thread cannot start (the
                              * same points; for tests) */
    int refine;              /* dlib: the features fsp_landmarks_refine moves on the
                              * surface near dlib's points, TOOL_REFINE_* (0: none) */
} tool_detect_opts;

#define TOOL_REFINE_EYES 1
#define TOOL_REFINE_MOUTH 2
#define TOOL_REFINE_NOSE 4

typedef struct tool_detection {
    fsp_landmarks_found found;   /* the five points (row, col, xyz, confidence); spacing
                                  * only from the geometric detector */
    tool_detector used;          /* TOOL_DETECTOR_DLIB or TOOL_DETECTOR_GEOMETRIC */
    int has68;
    double p68[68][5];           /* row, col, x, y, z of each of the 68 points */
    double conf68[68];
    unsigned char filled68[68];  /* 1 where the view saw deep into an opening (an eye
                                  * modelled as a hole, parted lips): xyz is then at the
                                  * depth of the surface round it, (row, col) where the
                                  * grid's ray meets the inside */
    double score;                /* dlib's score of the last view */
    int views;                   /* views drawn */
    int median_of;               /* dlib: the searches whose per-point median the 68 points
                                  * are (the final view, its companion and their mirrors
                                  * that showed the face; 1: one view's points) */
    double px68[68][2];          /* dlib: the 68 points in the final view's picture (x, y,
                                  * pixels, as dlib gives them): the median of views68 */
    double views68[TOOL_DLIB_VIEWS][68][2]; /* the first median_of: each search's points in
                                  * the final view's picture and labels, the final view's
                                  * own search first */
    double yaw, pitch;           /* degrees: the last view's direction from the grid's front
                                  * (positive yaw towards the subject's left) */
    double view_dir[3];          /* the last view's direction out of the face, grid units */
    char note[256];              /* why auto used the geometric detector, or "" */
} tool_detection;

/* The options every detection of this run takes (set by --detector and kin; zero: auto). */
extern tool_detect_opts tool_detect_options;

/* 1 when argv[*i] is --detector NAME or --refine-points WHICH (tool_detect_options'
 * detector or refine set, *i advanced to the value), 0 when it is neither, -1 after
 * printing a usage error. */
int tool_detect_option(int argc, char **argv, int *i);

/* 1 when a detection with `o` would try dlib: it is built, and asked for, or auto with its
 * model file readable (and not found unloadable already). */
int tool_detect_would_use_dlib(const tool_detect_opts *o);

/* Starts loading dlib's model in a thread when a detection with `o` would use it, so the
 * load overlaps the caller's other work (reading and scanning a mesh); the first
 * detection waits for it. */
void tool_detect_preload(const tool_detect_opts *o);

/* Starts the views' renderer in a thread when a detection with `o` would use dlib, and
 * draws a small grid with it the way the views of a grid with colour (`color`) or
 * without will be drawn, so that the renderer's set-up and its shader compiles overlap
 * the caller's work; the first view waits for it. The points found do not change. */
void tool_detect_warm(const tool_detect_opts *o, int color);

/* Waits for the threads tool_detect_preload and tool_detect_warm started. A process calls
 * it before it exits, after an error too: exit tears down Mesa's and dlib's state, and a
 * thread still creating its renderer or reading the model then crashes the exit. */
void tool_detect_finish(void);

/* The last successful detection of this run (for reports), or NULL. */
const tool_detection *tool_detect_last(void);

/* Makes `d`, a dlib detection on another grid of the same surface (xyz in the same
 * units: e.g. the coarser grid an import found the face on), the guide of the next
 * detections of `scan` while its samples stay as they are: their first view is the one
 * d's points give (their mirror plane, framed on them), and d's points stand in for the
 * first view's in the confidence. Where that view shows no face scoring
 * TOOL_DLIB_MIN_SCORE, the usual views follow. NULL d, or a d without 68 points, forgets
 * the guide. */
void tool_detect_guide(const tool_detection *d, const fsp_scan *scan);

/* The points of `scan`; 0, or -1 after printing an error that names `what`, the detectors
 * tried and --landmarks. */
int tool_detect(tool_detection *out, const fsp_scan *scan, const tool_detect_opts *o, const char *what);
/* The same with `hint` (what the user may give instead, e.g. "give --landmarks
 * FILE.fsl") ending the error; NULL: a hint naming --landmarks. */
int tool_detect_hinted(tool_detection *out, const fsp_scan *scan, const tool_detect_opts *o, const char *what,
                       const char *hint);

#endif
