/* include/facespline/refine.h — hierarchical refinement of the mask (Forsey & Bartels
 * 1988): local overlays over the mouth and the eyes whose control points are offsets in
 * the frame of the base surface, so an overlay rides on the base when the base moves.
 *
 * The model. An overlay (fsp_overlay in mask.h) covers the base knot spans
 * [u0, u1] x [w0, w1] with a uniform bicubic B-spline of knot spacing h = 2^-level:
 * knots u0 - 3h, ..., u1 + 3h along u (likewise along w), K = (u1 - u0) / h + 3 control
 * points per row. The three outer rings of that net are zero, so the overlay and its
 * first two derivatives vanish on the rectangle's border and outside it; the free control
 * points, rows = (u1 - u0) / h - 3 by cols = (w1 - w0) / h - 3, are the only ones stored.
 * Free control point (i, j) has the B-spline N_i(u) M_j(w) supported on
 * [u0 + i h, u0 + (i + 4) h] x [w0 + j h, w0 + (j + 4) h] and its Greville point
 * g_ij = (u0 + (i + 2) h, w0 + (j + 2) h). It holds an offset o = (o1, o2, o3) in the
 * orthonormal frame of the base surface S at g_ij:
 *     e1 = S_u / |S_u|,  n = (S_u x S_w) / |S_u x S_w|,  e2 = n x e1
 * (the identity frame where S_u or the normal vanishes), so its control point in model
 * space is D_ij = o1 e1 + o2 e2 + o3 n, and the refined surface is
 *     R(u, w) = S(u, w) + sum over overlays of sum_ij N_i(u) M_j(w) D_ij
 * (x y z; the texture coordinates s t are the base's). R is a sum of tensor-product
 * B-splines, so it is C2 wherever the base is, across every overlay border too. When an
 * action unit moves base control points the frames move with the surface and the offsets
 * stay: the overlays ride along with no data of their own.
 *
 * The regions. `mouth` and `eyes` (one overlay for both eyes and the bridge of the nose
 * between them, so the pair stays symmetric and the nose's root is refined with them) at
 * level 1 and, with two levels, a level-2 overlay over a smaller rectangle inside:
 *     mouth  level 1: u [5, 9] w [3, 10]  5 x 11 = 55    level 2: u [6, 8] w [4, 9]  5 x 17 = 85
 *     eyes   level 1: u [2, 6] w [3, 10]  5 x 11 = 55    level 2: u [3, 5] w [3, 10] 5 x 25 = 125
 * (the eye centres are at (4, 5) and (4, 8), the mouth corners at (7, 5) and (7, 8)). */
#ifndef FACESPLINE_REFINE_H
#define FACESPLINE_REFINE_H

#include <stddef.h>

#include "facespline/config.h"
#include "facespline/diag.h"
#include "facespline/mask.h"
#include "facespline/param.h"
#include "facespline/scan.h"

/* Region bits of fsp_refine_desc.regions. */
#define FSP_REFINE_MOUTH 1
#define FSP_REFINE_EYES 2
/* λ of the overlays' smoothness term when fsp_refine_desc.smooth is 0 (see fsp_refine_fit). */
#define FSP_REFINE_SMOOTH_DEFAULT 1e-2
/* Robust reweighting (fsp_refine_fit): FSP_REFINE_ROBUST_ROUNDS rounds when
 * fsp_refine_desc.robust is 0, Tukey's biweight with its cut at FSP_REFINE_ROBUST_C times
 * the residuals' robust standard deviation (1.4826 times their median). */
#define FSP_REFINE_ROBUST_ROUNDS 3
#define FSP_REFINE_ROBUST_C 4.685
/* Rounds of parameter correction per overlay when fsp_refine_desc.corrections is 0. */
#define FSP_REFINE_CORRECTIONS 1
/* The fold guard (fsp_refine_fit): an overlay whose refined surface turns its normal by
 * more than FSP_REFINE_FOLD_TURN degrees between neighbours FSP_REFINE_FOLD_STEPS to a knot
 * span apart where the base turns less is solved again with its smoothness term
 * FSP_REFINE_FOLD_STIFFEN times stiffer over the control points under the fold, at most
 * FSP_REFINE_FOLD_STIFFEN_MAX times; if it still folds then, its offsets are zero. */
#define FSP_REFINE_FOLD_TURN 45.0
#define FSP_REFINE_FOLD_STEPS 32
#define FSP_REFINE_FOLD_STIFFEN 4.0
#define FSP_REFINE_FOLD_STIFFEN_MAX 10
/* The closest-point guard (fsp_refine_fit): a region whose overlays leave the samples of
 * its level-1 rectangle farther from the surface than this many times the surface without
 * them (rms of the distances to the closest points) is left out. A safety net for a
 * refinement that fails, not a judge of small trades: the overlays let go of the samples
 * no smooth offset reaches, and on a closed mouth that costs the rms a few per cent. */
#define FSP_REFINE_WORSE 1.25
/* The guard measures every this-many-th sample of the rectangle in grid order (the rms is
 * an estimate that decides, not a figure reported as the fit's) from the refinement's last
 * parameters of each: a tenth of a refinement's time. */
#define FSP_REFINE_GUARD_EVERY 4
/* The weight of a feature hold: this many times the mean data weight per control point. */
#define FSP_REFINE_HOLD_WEIGHT 10.0

/* The shipped rectangle {u0, u1, w0, w1} of region `name` ("mouth", "eyes") at `level`.
 * Returns 1, or 0 (rect untouched) for an unknown name or level. */
int fsp_refine_region_rect(const char *name, int level, int rect[4]);

/* Appends an overlay `name` of `level` over the base spans rect = {u0, u1, w0, w1} with
 * zero offsets. Returns FSP_OK; FSP_E_RANGE for a level outside 1..FSP_REFINE_MAX_LEVEL,
 * a rectangle outside the domain or with fewer than one free control point a side;
 * FSP_E_TOO_LARGE past FSP_REFINE_MAX overlays or FSP_REFINE_MAX_CPS control points;
 * FSP_E_DUPLICATE when the mask has an overlay of that name and level already; FSP_E_SYNTAX
 * for a name that is empty, too long or holds other than [A-Za-z0-9_-]. On failure the
 * mask is left as it was. */
fsp_result fsp_refine_add(fsp_mask *mask, const char *name, int level, const int rect[4],
                          fsp_diag *diag);

/* Removes every overlay. */
void fsp_refine_clear(fsp_mask *mask);

/* The number of free control points of all overlays. */
int fsp_refine_cp_count(const fsp_mask *mask);

/* The Greville point of free control point (i, j) of overlay `o`. */
void fsp_refine_greville(const fsp_overlay *o, int i, int j, fsp_real *u, fsp_real *w);

/* The local frame of the base surface at (u, w): rows e1, e2, n (see above). */
void fsp_refine_frame(const fsp_mask *mask, fsp_real u, fsp_real w, fsp_real frame[3][3]);

/* Every overlay control point in model space: D_ij at world[3 (o->first + i o->cols + j)],
 * 3 * fsp_refine_cp_count(mask) values (at most 3 * FSP_REFINE_MAX_CPS). */
void fsp_refine_resolve(const fsp_mask *mask, fsp_real *world);

/* The sum of the overlays at (u, w) and its partials: out[0] the offset, then d/du,
 * d/dw, d2/du2, d2/dudw, d2/dw2 (x y z each). `world` is fsp_refine_resolve's output for
 * this mask, or NULL to compute the frames needed here (16 per overlay at most). */
void fsp_refine_offset(const fsp_mask *mask, const fsp_real *world, fsp_real u, fsp_real w,
                       fsp_real out[6][3]);

/* ---- fitting the overlays ---- */

typedef struct fsp_refine_desc {
    int regions;         /* FSP_REFINE_MOUTH | FSP_REFINE_EYES; 0: none (nothing is done) */
    int levels;          /* 1..FSP_REFINE_MAX_LEVEL; 0: 1 */
    fsp_real smooth;     /* λ >= 0; 0: FSP_REFINE_SMOOTH_DEFAULT; negative: no term */
    int keep_params;     /* nonzero: fit at params->uw as given, no parameter correction */
    int robust;          /* rounds of robust reweighting; 0: FSP_REFINE_ROBUST_ROUNDS;
                          * negative: none (the plain least-squares fit) */
    int corrections;     /* rounds of parameter correction onto the refined surface per
                          * overlay; 0: FSP_REFINE_CORRECTIONS; negative: none */
    int unfold;          /* the fold guard (see fsp_refine_fit): 0 on; negative: off */
    int keep_worse;      /* the closest-point guard (see fsp_refine_fit): 0 on, a region
                          * whose overlays leave its samples farther from the surface is
                          * left out; nonzero: kept */
} fsp_refine_desc;

typedef struct fsp_refine_overlay_report {
    char name[FSP_NAME_MAX];
    int level;
    int cps;             /* free control points */
    int samples;         /* samples in its rectangle outside the trims */
    fsp_real rms_before; /* |R(u, w) - p| over those samples before this overlay ... */
    fsp_real rms_after;  /* ... and after it, at the samples' (corrected) parameters (both
                          * at the parameters as they were before it when it is left out) */
    int stiffened;       /* times the fold guard stiffened it (0: the fit did not fold) */
    int dropped;         /* 1: it folded at the stiffest term too, and its offsets are zero */
    /* The closest-point guard, for its region (its overlays at every level together): rms
     * distance from the samples of the region's level-1 rectangle (the trims' too; every
     * FSP_REFINE_GUARD_EVERY-th in grid order) to
     * their closest points on the surface without the region's overlays and with them,
     * and 1 in `worse` when with them was more than FSP_REFINE_WORSE times without, so
     * that they were left out (offsets zero). */
    fsp_real closest_without, closest_with;
    int worse;
} fsp_refine_overlay_report;

typedef struct fsp_refine_report {
    int noverlays;
    fsp_refine_overlay_report overlay[FSP_REFINE_MAX];
} fsp_refine_report;

/* Scratch bytes fsp_refine_fit needs for this scan and these regions and levels. */
size_t fsp_refine_workspace_size(const fsp_scan *scan, const fsp_refine_desc *desc);

/* Replaces the overlays of `mask` by the regions of `desc` at levels 1..levels (mouth
 * then eyes, level by level) and fits each by least squares to the residual of the valid
 * samples in its rectangle that lie outside every trim: the residual from the refined
 * surface so far, at each sample's parameters. Those start as params->uw (not as the
 * closest points on the base: where the base lies farther behind the skin than its own
 * radius of curvature, as at the nasion of a head, the closest point jumps from one side
 * of the base's valley to the other between neighbouring samples, and an overlay fitted
 * there folds); after each overlay's solve, `corrections` rounds of parameter correction
 * move every sample of its rectangle to its closest point on the refined surface (this
 * overlay included, which lies close to the skin) and solve again; later overlays start
 * from the corrected parameters. keep_params: no correction, the fit at params->uw as
 * given. The base control points are not changed. The
 * normal equations are banded (half-bandwidth 3 cols + 3) and solved by banded Cholesky,
 * with the thin-plate term of fit.h on the overlay's full net (its zero rings included,
 * so where there are no data the offsets fade smoothly to zero), weighted λ σ with
 * σ = tr(CᵀWC) / tr(S), and a hold at the Greville values of each characteristic control
 * point inside the rectangle: a zero offset there with FSP_REFINE_HOLD_WEIGHT times the
 * mean weight per control point, so the features stay where the base fit put them. Then
 * `robust` rounds of iteratively reweighted least squares: each sample weighted by
 * Tukey's biweight of its residual after the last solve (see FSP_REFINE_ROBUST_C), so the
 * samples no smooth offset can reach (where lids meet the eyeballs, lashes, the rim of
 * the lips) stop pulling the surface. The fold guard (unless desc->unfold < 0): after each
 * solve the refined surface is checked for folds where the base has none (normals turning
 * by more than FSP_REFINE_FOLD_TURN between lattice neighbours 1 / FSP_REFINE_FOLD_STEPS
 * apart where the base's turn less); the thin-plate stencils over the control points
 * under such a fold are made FSP_REFINE_FOLD_STIFFEN times stiffer and the overlay solved
 * again, at most FSP_REFINE_FOLD_STIFFEN_MAX times, and an overlay that still folds then
 * is left at zero (report: stiffened, dropped); each solve after a correction starts from
 * the plain term again (where no term was asked for, smooth < 0, the stiffening starts
 * from FSP_REFINE_SMOOTH_DEFAULT's). Such folds come from residuals with a tangential part near the
 * rectangle's border, where the overlay must vanish: given parameters that lag the skin
 * (a pinned fit's below the mouth, where the base fit's own correction moved the samples
 * along) ask the overlay to compress the surface faster than it advances, and the
 * least-squares fit doubles back; after the correction the residuals lie along the
 * normals and the cause is gone, but a correction onto a folded surface keeps the fold.
 * The closest-point guard (unless desc->keep_worse): once every level is fitted, each
 * region (mouth, eyes: its overlays at every level together) is measured by the rms
 * distance from the valid samples whose given parameters lie in its level-1 rectangle,
 * the trims' too (the overlays change the surface there as well), to their closest points
 * on the surface (by damped Newton from the given parameters, or the distance at them
 * where that is smaller: a fit's rms_closest)
 * with its overlays and with their offsets zero; where with them is larger than
 * FSP_REFINE_WORSE times without, its offsets are left zero (report: closest_without,
 * closest_with, worse; rms_before and rms_after of its overlays then both the surface's
 * without them). The fit weighs the samples at their given parameters and lets the robust
 * rounds drop those no smooth offset reaches; where many such samples lie in a cavity the
 * base reached for, as through an open mouth, where the range grid sees past the lips
 * into the mouth (teeth, tongue) or an empty head, the overlays pull the surface off them by
 * far more than they bring the lips closer, and the mask would measure worse than its
 * own base.
 * `work` holds fsp_refine_workspace_size bytes, 8-byte aligned;
 * `report` may be NULL (its figures at each overlay's last, corrected, parameters). Returns FSP_OK; FSP_E_RANGE for bad levels or regions;
 * FSP_E_BUFFER for too little work memory; FSP_E_TOO_FEW_POINTS when an overlay has no
 * samples (diag names it); FSP_E_SINGULAR without the smoothness term when the samples do
 * not fix every control point. On failure `mask` is left as it was. */
fsp_result fsp_refine_fit(fsp_mask *mask, const fsp_scan *scan, const fsp_params *params,
                          const fsp_refine_desc *desc, void *work, size_t work_size,
                          fsp_refine_report *report, fsp_diag *diag);

#endif
