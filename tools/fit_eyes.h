/* tools/fit_eyes.h — `fit`'s eye trims from the detected lids: an open eye's hole follows
 * its lid outline (the 68 points 36-41, 42-47) on the fitted mask instead of the canonical
 * ellipse; a closed eye has no hole. */
#ifndef FIT_EYES_H
#define FIT_EYES_H

#include "facespline.h"
#include "detect.h"

/* Vertices a span of an eye's spline: 6 spans, 96 vertices (FSP_TRIM_MAX_POINTS 128). */
#define FIT_EYE_STEPS 16

/* An eye is closed when the gap between its lids, across the view, is under this
 * fraction of the eye's width (corner to corner, across the view): the eye aspect ratio
 * of Soukupova and Cech (2016), (|37-41| + |38-40|) / (2 |36-39|), whose blink detector
 * calls an eye closed under 0.2. Its lids then meet (or nearly) over skin the mask's
 * surface already follows, and a hole would cut that skin out. */
#define FIT_EYE_CLOSED 0.2

/* A lid point farther than this from the fitted surface, in eye distances, is not on the
 * lids the mask was fitted to (a detection gone astray): the canonical trim stays. The
 * lids lie on the skin; across an opening modelled as a hole the surface bridges from rim
 * to rim, so a lid point lies on it or a lid's thickness from it. The mouth's bound. */
#define FIT_EYE_FAR 0.25

enum { FIT_EYE_CANONICAL, FIT_EYE_LIDS, FIT_EYE_CLOSED_NONE };

typedef struct fit_eye_report {
    int detected;             /* the 68 points were there to decide by */
    int kind[2];              /* right, left: FIT_EYE_CANONICAL, _LIDS or _CLOSED_NONE */
    const char *note[2];      /* canonical although detected: why ("" otherwise) */
    double opening[2];        /* the lids' gap over the eye's width (NAN: not measured) */
    double uw[2][6][2];       /* the lid points on the fitted mask */
    double distance[2][6];    /* and their distances to it, in eye distances */
} fit_eye_report;

/* Sets the eye trims of `mask` (just fitted, its overlays not yet) from the lid points of
 * `d` (dlib's 68 points, their xyz in the mask's frame), each at its closest point on the
 * mask's surface (fit_trim_project): an eye whose opening is under FIT_EYE_CLOSED loses
 * its trim; an open one's trim becomes a closed centripetal spline through its six lid
 * points (fsp_mask_trim_spline). A detection without the 68 points, lid points off the
 * surface (FIT_EYE_FAR), out of order (a corner not beyond the lids' middles along w, an
 * upper lid point not above the lower one, the right eye not right of the left) or whose
 * outline crosses itself keep that eye's canonical trim, untouched. Fills `rep`; never
 * fails. */
void fit_eye_trims(fsp_mask *mask, const tool_detection *d, fit_eye_report *rep);

/* The report's line: JSON (", \"eye_trim\": ...") or text. */
void fit_eye_print(int json, const fit_eye_report *rep);

#endif
