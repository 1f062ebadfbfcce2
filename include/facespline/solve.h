/* include/facespline/solve.h — Cholesky for symmetric positive definite systems, dense
 * and banded, with several right-hand sides. The fit's normal equations CᵀC B = CᵀD are
 * solved here. Matrices are the caller's and are overwritten by their factor. */
#ifndef FACESPLINE_SOLVE_H
#define FACESPLINE_SOLVE_H

#include "facespline/config.h"
#include "facespline/diag.h"

/* Pivots below rel_tol * (largest diagonal entry) count as singular. 0 in a call means
 * this default. */
#define FSP_SOLVE_DEFAULT_TOL 1e-13

/* Solves A X = B for a dense n x n SPD matrix `a` (row-major; only the lower triangle is
 * read) and the n x nrhs matrix `b` (row-major), which is overwritten by X. On return
 * `a` holds the factor L in its lower triangle. Returns FSP_OK, or FSP_E_SINGULAR when a
 * pivot is not positive or is below rel_tol times the largest diagonal; diag then names
 * the pivot ("pivot 17") and *bad_pivot (when not NULL) is its 0-based index. On failure
 * `b` is left as it was. */
fsp_result fsp_solve_cholesky(fsp_real *a, int n, fsp_real *b, int nrhs, fsp_real rel_tol,
                              int *bad_pivot, fsp_diag *diag);

/* The same for a banded SPD matrix of half-bandwidth `bw` (a[i][j] = 0 for |i - j| > bw),
 * stored by rows of its lower band: ab[i * (bw + 1) + (bw - (i - j))] = a[i][j] for
 * i - bw <= j <= i (entries left of column 0 are ignored). Cost O(n bw²). */
fsp_result fsp_solve_cholesky_banded(fsp_real *ab, int n, int bw, fsp_real *b, int nrhs,
                                     fsp_real rel_tol, int *bad_pivot, fsp_diag *diag);

/* Index of a[i][j] (j <= i, i - j <= bw) in the banded layout above. */
#define FSP_BAND_INDEX(i, j, bw) ((i) * ((bw) + 1) + ((bw) - ((i) - (j))))

#endif
