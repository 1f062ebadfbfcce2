/* src/solve.c — Cholesky factorisation and solves, dense and banded. */
#include <assert.h>
#include <math.h>

#include "facespline/solve.h"
#include "solve_int.h"
#include "text_int.h"

static fsp_result singular(fsp_diag *diag, int *bad_pivot, int k, fsp_real pivot)
{
    if (bad_pivot)
        *bad_pivot = k;
    return fspi_diag_index(diag, k,
                           fspi_diag_fail(diag, FSP_E_SINGULAR, 0, "pivot",
                                          "pivot %d is %.3g: the matrix is singular or ill-conditioned",
                                          k, pivot));
}

fsp_result fsp_solve_cholesky(fsp_real *a, int n, fsp_real *b, int nrhs, fsp_real rel_tol,
                              int *bad_pivot, fsp_diag *diag)
{
    int i, j, k, c;
    fsp_real dmax = 0.0;
    assert(a && b && n > 0 && nrhs > 0);
    if (rel_tol <= 0.0)
        rel_tol = FSP_SOLVE_DEFAULT_TOL;
    for (i = 0; i < n; i++)
        if (fabs(a[i * n + i]) > dmax)
            dmax = fabs(a[i * n + i]);
    /* Right-looking factorisation of the lower triangle: a = L Lᵀ. */
    for (k = 0; k < n; k++) {
        fsp_real d = a[k * n + k];
        for (j = 0; j < k; j++)
            d -= a[k * n + j] * a[k * n + j];
        if (!(d > rel_tol * dmax))
            return singular(diag, bad_pivot, k, d);
        d = sqrt(d);
        a[k * n + k] = d;
        for (i = k + 1; i < n; i++) {
            fsp_real s = a[i * n + k];
            for (j = 0; j < k; j++)
                s -= a[i * n + j] * a[k * n + j];
            a[i * n + k] = s / d;
        }
    }
    /* L y = b, then Lᵀ x = y. */
    for (i = 0; i < n; i++)
        for (c = 0; c < nrhs; c++) {
            fsp_real s = b[i * nrhs + c];
            for (j = 0; j < i; j++)
                s -= a[i * n + j] * b[j * nrhs + c];
            b[i * nrhs + c] = s / a[i * n + i];
        }
    for (i = n - 1; i >= 0; i--)
        for (c = 0; c < nrhs; c++) {
            fsp_real s = b[i * nrhs + c];
            for (j = i + 1; j < n; j++)
                s -= a[j * n + i] * b[j * nrhs + c];
            b[i * nrhs + c] = s / a[i * n + i];
        }
    return FSP_OK;
}

/* The reciprocals of the first INV_MAX pivots are kept: row i's entries of L follow each
 * other, each waiting on the one before, and a multiplication waits less than a division. */
#define INV_MAX 1024

fsp_result fsp_solve_cholesky_banded(fsp_real *ab, int n, int bw, fsp_real *b, int nrhs,
                                     fsp_real rel_tol, int *bad_pivot, fsp_diag *diag)
{
    int i, j, k, c;
    fsp_real dmax = 0.0, inv[INV_MAX];
    assert(ab && b && n > 0 && bw >= 0 && nrhs > 0);
    if (rel_tol <= 0.0)
        rel_tol = FSP_SOLVE_DEFAULT_TOL;
#define AB(i, j) ab[FSP_BAND_INDEX(i, j, bw)]
    for (i = 0; i < n; i++)
        if (fabs(AB(i, i)) > dmax)
            dmax = fabs(AB(i, i));
    /* Row-oriented factorisation: for row i, L[i][j] for j in [i-bw, i]. Row r of the
     * band, indexed by column, is ab + r * bw (FSP_BAND_INDEX(r, c, bw) = r * bw + bw + c),
     * so the inner product runs over two contiguous rows. */
    for (i = 0; i < n; i++) {
        int j0 = i - bw < 0 ? 0 : i - bw;
        fsp_real *ri = ab + (size_t)i * (size_t)bw + (size_t)bw;
        for (j = j0; j <= i; j++) {
            int k0 = (j - bw > j0 ? j - bw : j0);
            const fsp_real *rj = ab + (size_t)j * (size_t)bw + (size_t)bw;
            fsp_real s = ri[j], s1 = 0, s2 = 0, s3 = 0;
            /* four partial sums: the products do not wait on each other */
            for (k = k0; k + 3 < j; k += 4) {
                s -= ri[k] * rj[k];
                s1 += ri[k + 1] * rj[k + 1];
                s2 += ri[k + 2] * rj[k + 2];
                s3 += ri[k + 3] * rj[k + 3];
            }
            for (; k < j; k++)
                s -= ri[k] * rj[k];
            s -= s1 + s2 + s3;
            if (j < i) {
                ri[j] = j < INV_MAX ? s * inv[j] : s / rj[j];
            } else {
                if (!(s > rel_tol * dmax))
                    return singular(diag, bad_pivot, i, s);
                ri[i] = sqrt(s);
                if (i < INV_MAX)
                    inv[i] = 1 / ri[i];
            }
        }
    }
    for (i = 0; i < n; i++) {
        int j0 = i - bw < 0 ? 0 : i - bw;
        for (c = 0; c < nrhs; c++) {
            fsp_real s = b[i * nrhs + c];
            for (j = j0; j < i; j++)
                s -= AB(i, j) * b[j * nrhs + c];
            b[i * nrhs + c] = s / AB(i, i);
        }
    }
    for (i = n - 1; i >= 0; i--) {
        int j1 = i + bw >= n ? n - 1 : i + bw;
        for (c = 0; c < nrhs; c++) {
            fsp_real s = b[i * nrhs + c];
            for (j = i + 1; j <= j1; j++)
                s -= AB(j, i) * b[j * nrhs + c];
            b[i * nrhs + c] = s / AB(i, i);
        }
    }
#undef AB
    return FSP_OK;
}

fsp_real fspi_select_kth(fsp_real *v, int n, int k)
{
    int lo = 0, hi = n - 1;
    while (lo < hi) {
        fsp_real pivot = v[(lo + hi) / 2];
        int i = lo, j = hi;
        while (i <= j) {
            while (v[i] < pivot)
                i++;
            while (v[j] > pivot)
                j--;
            if (i <= j) {
                fsp_real t = v[i];
                v[i] = v[j];
                v[j] = t;
                i++;
                j--;
            }
        }
        if (k <= j)
            hi = j;
        else if (k >= i)
            lo = i;
        else
            break;
    }
    return v[k];
}
