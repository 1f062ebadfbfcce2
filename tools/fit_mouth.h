/* tools/fit_mouth.h — `fit`'s mouth trim on an open mouth: the hole follows the inner lips
 * (the 68 points 60-67) on the fitted mask instead of the canonical lens. */
#ifndef FIT_MOUTH_H
#define FIT_MOUTH_H

#include "facespline.h"
#include "detect.h"

/* Vertices a span of the trim's spline: 8 spans, 96 vertices (FSP_TRIM_MAX_POINTS 128). */
#define FIT_MOUTH_STEPS 12

typedef struct fit_mouth_report {
    int open;                 /* the mouth was found open (the import's cut was made) */
    int inner;                /* the mask's mouth trim follows the inner lips */
    const char *note;         /* open but kept canonical: why ("" otherwise) */
    double uw[8][2];          /* open: the inner lip points 60-67 on the fitted mask */
    double distance[8];       /* and their distances to it, in eye distances */
} fit_mouth_report;

/* When `open`, replaces the trim named "mouth" of `mask` (just fitted, its overlays not
 * yet) by a closed spline through the inner lip points of `d` (dlib's 68 points, their
 * xyz in the mask's frame), each at its closest point on the mask's surface. A closed
 * mouth, a detection without the 68 points, or inner lips that do not make an outline
 * (out of order, crossing, off the surface by more than FIT_MOUTH_FAR eye distances)
 * keep the canonical trim, untouched. Fills `rep`; never fails. */
void fit_mouth_trim(fsp_mask *mask, const tool_detection *d, int open, fit_mouth_report *rep);

/* An inner lip point farther than this from the fitted surface, in eye distances, is not
 * on the lips the mask was fitted to (a detection gone astray): the canonical trim stays.
 * The surface bridges the opening, so a point on the lips' inner edge lies on it or a
 * lip's thickness (0.1) from it at most. */
#define FIT_MOUTH_FAR 0.25

/* The closest point (u, w) of the mask's surface to p (the mask's frame), its distance
 * returned: the nearest node of a lattice a quarter of a knot span apart over u0..u1,
 * w0..w1, then Newton from there (fsp_fit_project). The grid's parameters are not a
 * start: the fit's corrections moved the samples off them. The mouth's and the eyes'
 * trims (fit_eyes.h) place their points so. */
double fit_trim_project(const fsp_mask *mask, const double p[3], double u0, double u1, double w0,
                        double w1, double *u, double *w);

/* The report's line: JSON (", \"mouth_trim\": ...") or text. */
void fit_mouth_print(int json, const fit_mouth_report *rep);

#endif
