/* include/facespline/config.h — the one configuration header: number type and fixed sizes.
 *
 * The core computes in double precision. The sizes the paper fixes (a 13 x 16 net of
 * order 4 in both directions) are compile-time constants, so every array of the core
 * has a size known at compile time and the library never allocates. */
#ifndef FACESPLINE_CONFIG_H
#define FACESPLINE_CONFIG_H

#define FSP_VERSION_STRING "0.1.0"

/* The number type of the core. Changing it is not supported. */
typedef double fsp_real;

/* The canonical mask: rows run down the face (parameter u), columns across (parameter w). */
#define FSP_MASK_ROWS 13
#define FSP_MASK_COLS 16
#define FSP_MASK_ORDER 4
#define FSP_MASK_CPS (FSP_MASK_ROWS * FSP_MASK_COLS)
/* Knot counts and parameter domains of the canonical mask: u in [0, 10], w in [0, 13]. */
#define FSP_MASK_KNOTS_U (FSP_MASK_ROWS + FSP_MASK_ORDER)
#define FSP_MASK_KNOTS_W (FSP_MASK_COLS + FSP_MASK_ORDER)
#define FSP_MASK_UMAX ((fsp_real)(FSP_MASK_ROWS - FSP_MASK_ORDER + 1))
#define FSP_MASK_WMAX ((fsp_real)(FSP_MASK_COLS - FSP_MASK_ORDER + 1))
/* Values fitted per control point: x y z (geometry) and s t (texture coordinates). */
#define FSP_MASK_DIM 5

/* Refinement overlays (facespline/refine.h): at most FSP_REFINE_MAX overlays on one mask,
 * each subdivided 2^level times with 1 <= level <= FSP_REFINE_MAX_LEVEL, and at most
 * FSP_REFINE_MAX_CPS free control points in all overlays of a mask together (24 KB of
 * offsets inside fsp_mask; the shipped regions at two levels use 280). */
#define FSP_REFINE_MAX 4
#define FSP_REFINE_MAX_LEVEL 2
#define FSP_REFINE_MAX_CPS 1024

/* The highest B-spline order the general basis code supports (order = degree + 1). */
#define FSP_ORDER_MAX 6

/* The largest range grid: 512 x 512 samples. */
#define FSP_SCAN_MAX_ROWS 512
#define FSP_SCAN_MAX_COLS 512
#define FSP_SCAN_MAX_SAMPLES (FSP_SCAN_MAX_ROWS * FSP_SCAN_MAX_COLS)

#endif
