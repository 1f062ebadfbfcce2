/* src/bspline.c — knots, Cox–de Boor basis with derivatives, curve and surface evaluation.
 * The basis is the triangular scheme of Piegl & Tiller (The NURBS Book, A2.2 and A2.3). */
#include <assert.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "facespline/bspline.h"
#include "text_int.h"

int fsp_knots_clamped(fsp_real *knots, int n, int order)
{
    int i, m = n + order, last = n - order + 1;
    assert(order >= 2 && order <= FSP_ORDER_MAX && n >= order);
    for (i = 0; i < m; i++) {
        int v = i - order + 1;
        knots[i] = (fsp_real)(v < 0 ? 0 : v > last ? last : v);
    }
    return m;
}

fsp_result fsp_knots_check(const fsp_real *knots, int n, int order, fsp_diag *diag)
{
    int i, run = 1, m = n + order;
    if (order < 2 || order > FSP_ORDER_MAX || n < order)
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "order",
                             "order %d with %d control points is not supported", order, n);
    for (i = 0; i < m; i++) {
        if (!isfinite(knots[i]))
            return fspi_diag_index(diag, i, fspi_diag_fail(diag, FSP_E_NOT_FINITE, 0, "knot",
                                                           "knot %d is not finite", i));
        if (i > 0 && knots[i] < knots[i - 1])
            return fspi_diag_index(diag, i, fspi_diag_fail(diag, FSP_E_RANGE, 0, "knot",
                                                           "knot %d decreases", i));
        run = i > 0 && knots[i] == knots[i - 1] ? run + 1 : 1;
        if (run > order)
            return fspi_diag_index(diag, i, fspi_diag_fail(diag, FSP_E_RANGE, 0, "knot",
                                                           "knot %d repeated more than %d times",
                                                           i, order));
    }
    if (!(knots[n] > knots[order - 1]))
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "knot", "empty domain");
    return FSP_OK;
}

int fsp_bspline_span(const fsp_real *knots, int n, int order, fsp_real t)
{
    int lo = order - 1, hi = n, mid;
    if (!(t > knots[lo]))
        t = knots[lo];
    if (t >= knots[n]) {
        /* The right end belongs to the last non-empty span. */
        int i = n - 1;
        while (i > lo && knots[i] == knots[n])
            i--;
        return i;
    }
    /* knots[lo] <= t < knots[hi]: find i with knots[i] <= t < knots[i+1]. */
    while (hi - lo > 1) {
        mid = (lo + hi) / 2;
        if (t < knots[mid])
            hi = mid;
        else
            lo = mid;
    }
    return lo;
}

void fsp_bspline_basis(const fsp_real *knots, int order, int span, fsp_real t, int nderiv,
                       fsp_real *out)
{
    int p = order - 1, j, r, k;
    fsp_real ndu[FSP_ORDER_MAX][FSP_ORDER_MAX];
    fsp_real left[FSP_ORDER_MAX], right[FSP_ORDER_MAX];
    fsp_real a[2][FSP_ORDER_MAX];
    assert(order >= 1 && order <= FSP_ORDER_MAX && nderiv >= 0 && nderiv < order);

    if (nderiv == 0) {
        /* Values only (the fit's inner loop): the plain triangle, The NURBS Book A2.2. */
        out[0] = 1.0;
        for (j = 1; j <= p; j++) {
            fsp_real saved = 0.0;
            left[j] = t - knots[span + 1 - j];
            right[j] = knots[span + j] - t;
            for (r = 0; r < j; r++) {
                fsp_real tmp = out[r] / (right[r + 1] + left[j - r]);
                out[r] = saved + right[r + 1] * tmp;
                saved = left[j - r] * tmp;
            }
            out[j] = saved;
        }
        return;
    }

    ndu[0][0] = 1.0;
    for (j = 1; j <= p; j++) {
        fsp_real saved = 0.0;
        left[j] = t - knots[span + 1 - j];
        right[j] = knots[span + j] - t;
        for (r = 0; r < j; r++) {
            fsp_real tmp;
            ndu[j][r] = right[r + 1] + left[j - r]; /* lower triangle: knot differences */
            tmp = ndu[r][j - 1] / ndu[j][r];
            ndu[r][j] = saved + right[r + 1] * tmp;
            saved = left[j - r] * tmp;
        }
        ndu[j][j] = saved;
    }
    for (j = 0; j <= p; j++)
        out[j] = ndu[j][p];

    for (r = 0; r <= p; r++) {
        int s1 = 0, s2 = 1;
        a[0][0] = 1.0;
        for (k = 1; k <= nderiv; k++) {
            fsp_real d = 0.0;
            int rk = r - k, pk = p - k, j1, j2, jj;
            if (r >= k) {
                a[s2][0] = a[s1][0] / ndu[pk + 1][rk];
                d = a[s2][0] * ndu[rk][pk];
            }
            j1 = rk >= -1 ? 1 : -rk;
            j2 = r - 1 <= pk ? k - 1 : p - r;
            for (jj = j1; jj <= j2; jj++) {
                a[s2][jj] = (a[s1][jj] - a[s1][jj - 1]) / ndu[pk + 1][rk + jj];
                d += a[s2][jj] * ndu[rk + jj][pk];
            }
            if (r <= pk) {
                a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
                d += a[s2][k] * ndu[r][pk];
            }
            out[k * order + r] = d;
            jj = s1;
            s1 = s2;
            s2 = jj;
        }
    }
    /* Multiply by p! / (p - k)!. */
    r = p;
    for (k = 1; k <= nderiv; k++) {
        for (j = 0; j <= p; j++)
            out[k * order + j] *= (fsp_real)r;
        r *= p - k;
    }
}

void fsp_bspline_curve_eval(const fsp_real *cp, int n, int dim, const fsp_real *knots, int order,
                            fsp_real t, int nderiv, fsp_real *out)
{
    fsp_real basis[FSP_ORDER_MAX * FSP_ORDER_MAX];
    int span = fsp_bspline_span(knots, n, order, t), d, j, c;
    fsp_bspline_basis(knots, order, span, t, nderiv, basis);
    for (d = 0; d <= nderiv; d++)
        for (c = 0; c < dim; c++) {
            fsp_real s = 0.0;
            for (j = 0; j < order; j++)
                s += basis[d * order + j] * cp[(span - order + 1 + j) * dim + c];
            out[d * dim + c] = s;
        }
}

/* Accumulates sum_i sum_j Nu_i^(du) Nw_j^(dw) P_ij into out (dim values). */
static void tensor(const fsp_surface *s, int su, int sw, const fsp_real *bu, const fsp_real *bw,
                   fsp_real *out)
{
    int i, j, c, r0 = su - s->order_u + 1, c0 = sw - s->order_w + 1;
    for (c = 0; c < s->dim; c++)
        out[c] = 0.0;
    for (i = 0; i < s->order_u; i++) {
        const fsp_real *row = s->cp + ((size_t)(r0 + i) * (size_t)s->cols + (size_t)c0) * (size_t)s->dim;
        for (j = 0; j < s->order_w; j++) {
            fsp_real b = bu[i] * bw[j];
            for (c = 0; c < s->dim; c++)
                out[c] += b * row[j * s->dim + c];
        }
    }
}

void fsp_surface_eval2(const fsp_surface *s, fsp_real u, fsp_real w, fsp_real *point,
                       fsp_real *du, fsp_real *dw, fsp_real *duu, fsp_real *duw, fsp_real *dww)
{
    fsp_real bu[3 * FSP_ORDER_MAX], bw[3 * FSP_ORDER_MAX];
    int su = fsp_bspline_span(s->knots_u, s->rows, s->order_u, u);
    int sw = fsp_bspline_span(s->knots_w, s->cols, s->order_w, w);
    int nd = duu || duw || dww ? 2 : du || dw ? 1 : 0;
    int ndu = nd < s->order_u ? nd : s->order_u - 1, ndw = nd < s->order_w ? nd : s->order_w - 1;
    const fsp_real zero[3 * FSP_ORDER_MAX] = { 0 };
    fsp_bspline_basis(s->knots_u, s->order_u, su, u, ndu, bu);
    fsp_bspline_basis(s->knots_w, s->order_w, sw, w, ndw, bw);
#define ROW_U(k) ((k) <= ndu ? bu + (k) * s->order_u : zero)
#define ROW_W(k) ((k) <= ndw ? bw + (k) * s->order_w : zero)
    if (point)
        tensor(s, su, sw, bu, bw, point);
    if (du)
        tensor(s, su, sw, ROW_U(1), bw, du);
    if (dw)
        tensor(s, su, sw, bu, ROW_W(1), dw);
    if (duu)
        tensor(s, su, sw, ROW_U(2), bw, duu);
    if (duw)
        tensor(s, su, sw, ROW_U(1), ROW_W(1), duw);
    if (dww)
        tensor(s, su, sw, bu, ROW_W(2), dww);
#undef ROW_U
#undef ROW_W
}

void fsp_surface_eval(const fsp_surface *s, fsp_real u, fsp_real w, fsp_real *point,
                      fsp_real *du, fsp_real *dw)
{
    fsp_surface_eval2(s, u, w, point, du, dw, NULL, NULL, NULL);
}

int fsp_surface_normal(const fsp_surface *s, fsp_real u, fsp_real w, fsp_real normal[3])
{
    fsp_real du[FSP_MASK_DIM > 8 ? FSP_MASK_DIM : 8], dw[FSP_MASK_DIM > 8 ? FSP_MASK_DIM : 8];
    fsp_real n[3], len;
    assert(s->dim >= 3 && s->dim <= 8);
    fsp_surface_eval(s, u, w, NULL, du, dw);
    n[0] = du[1] * dw[2] - du[2] * dw[1];
    n[1] = du[2] * dw[0] - du[0] * dw[2];
    n[2] = du[0] * dw[1] - du[1] * dw[0];
    len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(len > 0.0)) {
        normal[0] = normal[1] = normal[2] = 0.0;
        return 0;
    }
    normal[0] = n[0] / len;
    normal[1] = n[1] / len;
    normal[2] = n[2] / len;
    return 1;
}

fsp_real fsp_bspline_greville(const fsp_real *knots, int order, int i)
{
    fsp_real s = 0.0;
    int j;
    for (j = 1; j < order; j++)
        s += knots[i + j];
    return s / (fsp_real)(order - 1);
}
