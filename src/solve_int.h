/* src/solve_int.h — numerical helpers shared by the core's modules (not public). */
#ifndef FSP_SOLVE_INT_H
#define FSP_SOLVE_INT_H

#include "facespline/config.h"

/* The k-th smallest of v[0..n) (0 <= k < n; v is reordered): Hoare's selection, the
 * medians and percentiles of the landmark detector and the overlays' robust fit. */
fsp_real fspi_select_kth(fsp_real *v, int n, int k);

#endif
