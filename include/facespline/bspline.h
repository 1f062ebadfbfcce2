/* include/facespline/bspline.h — knots, Cox–de Boor basis and its derivatives, curve and
 * surface evaluation. General in order (2..FSP_ORDER_MAX) and size; the canonical mask is
 * one use of it. Nothing here allocates: every array is the caller's.
 *
 * Conventions: `order` k = degree + 1; a spline with n control points has n + k knots.
 * A clamped uniform knot vector has k equal knots at each end and interior knots at the
 * integers, so its domain is [0, n - k + 1]. */
#ifndef FACESPLINE_BSPLINE_H
#define FACESPLINE_BSPLINE_H

#include "facespline/config.h"
#include "facespline/diag.h"

/* Writes the n + order knots of the clamped uniform vector for n control points:
 * 0 (order times), 1, 2, ..., n - order, then n - order + 1 (order times).
 * Needs 2 <= order <= FSP_ORDER_MAX and n >= order. Returns the number written. */
int fsp_knots_clamped(fsp_real *knots, int n, int order);

/* Checks a knot vector: non-decreasing, finite, no knot repeated more than `order`
 * times, and a non-empty domain. Returns FSP_OK or FSP_E_RANGE (diag names the knot). */
fsp_result fsp_knots_check(const fsp_real *knots, int n, int order, fsp_diag *diag);

/* The index i of the knot span [knots[i], knots[i+1]) holding t, for a spline with n
 * control points: order - 1 <= i <= n - 1. t is clamped into the domain first, and the
 * right end of the domain belongs to the last non-empty span. */
int fsp_bspline_span(const fsp_real *knots, int n, int order, fsp_real t);

/* The `order` non-zero basis functions N[span-order+1 .. span] at t and their first
 * `nderiv` derivatives (0 <= nderiv < order): out[d * order + j] is the d-th derivative
 * of N[span - order + 1 + j]. `out` holds (nderiv + 1) * order values. */
void fsp_bspline_basis(const fsp_real *knots, int order, int span, fsp_real t, int nderiv,
                       fsp_real *out);

/* A curve with n control points of `dim` values each (cp[i * dim + c]).
 * out[d * dim + c] is the d-th derivative at t, d = 0..nderiv (nderiv < order). */
void fsp_bspline_curve_eval(const fsp_real *cp, int n, int dim, const fsp_real *knots, int order,
                            fsp_real t, int nderiv, fsp_real *out);

/* A tensor-product surface: `rows` control points along u (knots_u, order_u) and `cols`
 * along w (knots_w, order_w); control point (r, c) has `dim` values at
 * cp[(r * cols + c) * dim]. out must hold 3 * dim values: the point S, dS/du, dS/dw. */
typedef struct fsp_surface {
    const fsp_real *cp;
    int rows, cols, dim;
    const fsp_real *knots_u, *knots_w;
    int order_u, order_w;
} fsp_surface;

void fsp_surface_eval(const fsp_surface *s, fsp_real u, fsp_real w, fsp_real *point,
                      fsp_real *du, fsp_real *dw);

/* Second partials as well (each may be NULL): Suu, Suw, Sww, dim values each. */
void fsp_surface_eval2(const fsp_surface *s, fsp_real u, fsp_real w, fsp_real *point,
                       fsp_real *du, fsp_real *dw, fsp_real *duu, fsp_real *duw, fsp_real *dww);

/* The unit normal dS/du x dS/dw of the first three values (x y z) at (u, w); returns 0
 * and writes (0, 0, 0) where the surface is degenerate (zero cross product). */
int fsp_surface_normal(const fsp_surface *s, fsp_real u, fsp_real w, fsp_real normal[3]);

/* The Greville abscissa of control point i: the mean of knots[i+1 .. i+order-1]. The
 * basis function of an interior control point of a uniform spline peaks there. */
fsp_real fsp_bspline_greville(const fsp_real *knots, int order, int i);

#endif
