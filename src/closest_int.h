/* src/closest_int.h — the closest point on a parametric surface by damped Newton, shared
 * by the fit's projection (src/fit.c) and the overlays' correction round (src/refine.c)
 * (private: fspi_ prefix, in no public header). */
#ifndef FACESPLINE_CLOSEST_INT_H
#define FACESPLINE_CLOSEST_INT_H

#include "facespline/config.h"

/* Evaluates the surface at (u, w) into s: s[0] the point, s[1] and s[2] its u and w
 * derivatives and, when second is non-zero, s[3..5] the uu, uw and ww ones. */
typedef void (*fspi_surface_eval)(const void *ctx, fsp_real u, fsp_real w, int second,
                                  fsp_real s[6][3]);

/* The closest point of the surface to p from (*u, *w), clamped to [0, umax] x [0, wmax]:
 * Newton's step on the squared distance (Gauss-Newton where its Hessian is not positive
 * definite), halved up to 12 times until the distance falls, at most 20 steps; updates
 * (*u, *w) and returns the distance. */
fsp_real fspi_closest_newton(fspi_surface_eval eval, const void *ctx, const fsp_real p[3],
                             fsp_real umax, fsp_real wmax, fsp_real *u, fsp_real *w);

#endif
