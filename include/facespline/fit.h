/* include/facespline/fit.h — least-squares fit of the canonical mask to a range grid,
 * B = (CᵀC)⁻¹ CᵀD, fitting x y z and the texture coordinates s t together.
 *
 * The texture coordinates of sample (g, h) of an R x C grid are s = h / (C - 1),
 * t = g / (R - 1): the grid seen as an image, which is how a cylindrical scanner's colour
 * texture is laid out.
 *
 * Two paths give the same answer (to rounding) where both apply:
 *   separable  a complete grid with separable parameters: C = Bu ⊗ Bw, so the normal
 *              equations split into a 13 x 13 and a 16 x 16 system (O(R C) work).
 *   general    per-sample parameters, weights and missing samples: the 208 x 208 normal
 *              matrix is banded (half-bandwidth 3 * 16 + 3 = 51) and solved by banded
 *              Cholesky.
 * Smoothness term. The normal equations can get a small thin-plate penalty on the
 * control net,
 *     (CᵀWC + λ σ S) B = CᵀWD,   S = Σ_k a_k a_kᵀ,   σ = tr(CᵀWC) / tr(S),
 * where the stencils a_k are the second divided differences of the net over the
 * Greville abscissae of its rows (u: 0, 1/3, 1, 2, ..., 9, 29/3, 10) and columns
 * (w: 0, 1/3, 1, ..., 12, 38/3, 13): for every control point not on the border of its
 * column, 2/(h0 + h1) [(P[r+1] - P[r]) / h1 - (P[r] - P[r-1]) / h0] with h0, h1 the
 * Greville steps, likewise along each row, and for every cell of the net the twist
 * √2 (P[r+1][c+1] - P[r+1][c] - P[r][c+1] + P[r][c]) / (hu hw) (counted twice, as in the
 * thin-plate energy ∫ S_uu² + 2 S_uw² + S_ww²). σ makes λ dimensionless: λ = 1 weighs the
 * penalty like the data on the average control point. S vanishes exactly on nets whose
 * control points are an affine function of their Greville abscissae (planes: a plane's
 * data are fitted exactly, holes or not), so a control point without data takes the
 * smooth continuation of its neighbours, and with λ > 0 an empty knot span is no error.
 *
 * Which control points the data decide. Let A = CᵀWC (over the valid samples of weight
 * > 0) and m = tr(A) / 208 its mean diagonal. A is factorised by Cholesky in the order of
 * the control points, (row, col) at row * 16 + col; pivot i is the part of A[i][i] that
 * the control points before i do not explain, a control point whose pivot is at most
 * FSP_FIT_AUTO_PIVOT m is dropped (its row and column of the factor are zero), and the
 * later pivots are those of A without the dropped points. A dropped control point is one
 * the data alone do not decide: a control point with no valid sample in its support (the
 * 4 x 4 knot cells where its basis function is not zero, fewer at the border) has
 * A[i][i] = 0 and is always one; so is one whose samples all lie where its basis is
 * nearly zero, or that only the data of its neighbours pin down. The pivot is the
 * precision the data give the control point: noise in the samples reaches a control point
 * with pivot p about √(m / p) times as strongly as one with pivot m, so the floor 1e-3
 * drops the points the data would move some 30 times more than an average one. (Measured:
 * the complete 200 x 200 synthetic face's smallest pivot is 0.11 m, a 16 x 16 grid's
 * 0.0017 m; at a floor of 1e-4 the pinned, corrected fit of Fran's scan kept a control
 * point of pivot 6e-4 m without the term and threw a sample 45 mm off the surface.) On
 * the separable path A = Nu ⊗ Nw and the pivots are the products of the pivots of the
 * two small matrices, so the test costs nothing there when no point is dropped.
 *
 * The floor: control points the data barely cover. A control point can pass the pivot
 * test and still rest on a few samples at the far edge of its support (a scan cut inside
 * the mask's outer knot span); least squares then follows those samples and the surface
 * beyond them swings out. Its coverage is A[i][i] / tr(A) against the share samples
 * spread evenly over the domain would give it, ∫B_r² ∫B_c² / (Σ_r' ∫B_r'² Σ_c' ∫B_c'²)
 * over u in [0, 10] and w in [0, 13] (1 for even samples, 0 for an empty support). With
 * auto, every stencil a_k of S that touches a control point of coverage below
 * c0 = FSP_FIT_FLOOR_COVERAGE (fsp_fit_desc.floor_coverage) is added as
 * FSP_FIT_FLOOR_LAMBDA σ ω_k a_k a_kᵀ, ω_k the largest (1 - coverage / c0) of its control
 * points; where every coverage is at least c0 nothing is added and the fit is the one
 * described below, bit for bit. The pivots, the counts and the refusals are those of A
 * alone.
 *
 * The smoothness of a fit (fsp_fit_desc.smooth):
 *   auto (0, the default)  λ = 0, the plain least-squares fit B = (CᵀWC)⁻¹ CᵀWD (with the
 *              floor above where it applies), when the data decide every control
 *              point; a complete grid with separable parameters
 *              then takes the separable path (two small systems). Otherwise
 *              λ = FSP_FIT_SMOOTH_DEFAULT on the whole net, on the band. The fit is
 *              refused with FSP_E_TOO_FEW_POINTS, the mask left as it was, when the grid
 *              holds fewer valid samples than the 208 control points (diag field
 *              "points") or when more than FSP_FIT_AUTO_MAX_UNDETERMINED control points
 *              are not decided by the data (field "cp", index the first of them): the
 *              smoothness term alone would shape them. The counts are decided on the
 *              fit before parameter correction; the correction rounds decide λ each anew
 *              and never refuse.
 *   λ > 0      the term with that λ in every solve, whatever the data decide; the report
 *              still counts the undetermined control points and says when auto would
 *              have refused (auto_refuses), so that a caller can warn.
 *   FSP_FIT_SMOOTH_NONE (negative)  no term: the plain fit, which fails with
 *              FSP_E_TOO_FEW_POINTS when a knot span holds no data and FSP_E_SINGULAR
 *              when a control point's pivot falls below the solver's tolerance.
 * With λ > 0 the separable path keeps its O(R C) separable assembly (Cᵀ D = Buᵀ D Bw,
 * CᵀC = Nu ⊗ Nw), puts Nu ⊗ Nw and λ σ S into the 208 x 208 band and solves that by
 * banded Cholesky (the sum of Kronecker products does not split); both paths still give
 * the same control points.
 *
 * Optional parameter correction: each round moves the samples' parameters towards their
 * closest surface points (FSP_FIT_PROJECT_STEPS Gauss–Newton steps on u, w from the
 * current values, evaluated on the bicubic polynomials of the fitted surface's knot
 * cells, a step kept only where it does not raise the distance, over-relaxed by
 * FSP_FIT_CORRECT_RELAX) and refits on the general path. With pinned parameters
 * (params->kind == FSP_PARAM_PINNED or FSP_PARAM_REGISTERED) the samples whose (u, w) lie within
 * hold_radius knot spans (max norm) of the Greville values of the four characteristic
 * control points, (4, 5), (4, 8), (7, 5), (7, 8) — the features and the AU regions
 * around them — keep their pinned parameters; the others are corrected.
 * The first round starts with a coarse stage (unless fsp_fit_desc.coarse < 0): the
 * samples of every step-th row and column (step = the shorter side / FSP_FIT_COARSE_SAMPLES,
 * 1 under twice that) are projected and refitted alone, round after round from the first
 * fit's surface, each coarse sample after the first round adding FSP_FIT_COARSE_MOMENTUM
 * times its previous round's move to the relaxed step (heavy-ball momentum: the rounds
 * converge linearly and slowly, the moves keep their direction), until a round lowers
 * their summed squared distance by less than FSP_FIT_COARSE_GAIN (at most
 * FSP_FIT_COARSE_ROUNDS rounds); every other corrected sample
 * then moves by the bilinear blend of the moves of the valid coarse samples around it
 * (held ones move 0), and the round refits on all samples. Plain rounds converge slowly
 * where the samples have far to slide (a pinned window cut off round the features); the
 * coarse rounds cost a sixteenth of the assembly each on a 200 x 200 grid. With step 1
 * the first round is k + 1 projections and refits of every sample (k =
 * report.coarse_rounds), the first k with the momentum. */
#ifndef FACESPLINE_FIT_H
#define FACESPLINE_FIT_H

#include <stddef.h>

#include "facespline/config.h"
#include "facespline/diag.h"
#include "facespline/mask.h"
#include "facespline/param.h"
#include "facespline/scan.h"

#define FSP_FIT_MAX_CORRECTIONS 16

/* fsp_fit_desc.smooth: automatic (the default), none; the λ auto uses where the data do
 * not decide every control point (see above). */
#define FSP_FIT_SMOOTH_AUTO 0.0
#define FSP_FIT_SMOOTH_NONE (-1.0)
#define FSP_FIT_SMOOTH_DEFAULT 1e-4
/* The auto rule (see above): a control point whose pivot of CᵀWC is at most
 * FSP_FIT_AUTO_PIVOT times the mean diagonal is not decided by the data, and auto refuses
 * a fit with more than FSP_FIT_AUTO_MAX_UNDETERMINED such control points (of 208: about a
 * tenth of the net; a hole over 7 x 8 of the 10 x 13 knot cells empties the supports of
 * 4 x 5 control points). */
#define FSP_FIT_AUTO_PIVOT 1e-3
#define FSP_FIT_AUTO_MAX_UNDETERMINED 20
/* The floor (see above): auto smooths, locally, the control points whose support holds
 * less than FSP_FIT_FLOOR_COVERAGE of the data that samples spread evenly over the domain
 * would give it, with the thin-plate stencils that touch them at λ up to
 * FSP_FIT_FLOOR_LAMBDA (weighing the term like the data on the average control point). */
#define FSP_FIT_FLOOR_COVERAGE 0.1
#define FSP_FIT_FLOOR_LAMBDA 1.0
/* Half-width (knot spans, max norm in (u, w)) of the region around each pinned feature
 * that parameter correction leaves alone, when fsp_fit_desc.hold_radius is 0: the square
 * of one knot span centred on each feature. */
#define FSP_FIT_HOLD_DEFAULT 0.5
/* Gauss–Newton steps of one sample's projection in a correction round, at most (the
 * rounds continue from there: more steps per round measured no better on the synthetic
 * face), and the over-relaxation of the parameter update: a corrected sample moves
 * FSP_FIT_CORRECT_RELAX times the step to its projection (1.5 reaches in three rounds
 * what plain correction, 1.0, reaches in five there). */
#define FSP_FIT_PROJECT_STEPS 1
#define FSP_FIT_CORRECT_RELAX 1.5
/* The coarse stage of the first correction round: on grids of at least twice
 * FSP_FIT_COARSE_SAMPLES rows and columns, every step-th row and column (about
 * FSP_FIT_COARSE_SAMPLES along the shorter side) is corrected in rounds of its own until
 * a round lowers their error by less than the fraction FSP_FIT_COARSE_GAIN, at most
 * FSP_FIT_COARSE_ROUNDS rounds, each move after the first round adding
 * FSP_FIT_COARSE_MOMENTUM times the sample's previous move. (Measured: without momentum
 * a 1 % gain took 13 rounds on the 200 x 200 synthetic face and left Fran 0.774 mm
 * rms_closest; momentum 0.5 with a 3 % gain takes 9 and leaves her 0.783 mm, with 2 %
 * 10 and 0.757 mm; momentum 0.6 and more oscillates and stops early, 0.9 mm.) */
#define FSP_FIT_COARSE_SAMPLES 50
#define FSP_FIT_COARSE_GAIN 0.03
#define FSP_FIT_COARSE_ROUNDS 40
#define FSP_FIT_COARSE_MOMENTUM 0.5

typedef enum fsp_fit_path {
    FSP_FIT_AUTO,      /* separable when it applies, general otherwise (the default) */
    FSP_FIT_SEPARABLE, /* FSP_E_UNSUPPORTED when it does not apply */
    FSP_FIT_GENERAL
} fsp_fit_path;

/* fsp_fit_desc.round_fn: called by fsp_fit_grid after the fit before correction
 * (round 0) and after each correction round k, with that round's surface (`mask`: the
 * output's trims and texture, the round's control points) and the samples' parameters it
 * was fitted at (`uw`, one (u, w) pair per sample, r * cols + c). Both are valid only
 * during the call and must not be changed; the fit goes on when it returns. It sees what
 * report.round[k] measures (fsp_fit_errors_compute on `mask` with `uw` gives those
 * figures), so a caller can measure the rounds elsewhere, e.g. on another thread, and
 * run the fit itself with skip_errors. A fit that fails after some rounds has called it
 * for those rounds. */
typedef void (*fsp_fit_round_fn)(void *user, int round, const fsp_mask *mask,
                                 const fsp_real (*uw)[2]);

typedef struct fsp_fit_desc {
    fsp_fit_path path;
    int corrections;         /* rounds of parameter correction, 0..FSP_FIT_MAX_CORRECTIONS */
    const float *weights;    /* one per sample (r * cols + c), >= 0; NULL: all 1 */
    fsp_real rel_tol;        /* Cholesky pivot tolerance; 0: FSP_SOLVE_DEFAULT_TOL */
    int skip_errors;         /* compute no error figures (report.errors and rounds stay 0): for timing */
    fsp_real smooth;         /* λ of the smoothness term, > 0; 0: auto (see above);
                              * FSP_FIT_SMOOTH_NONE (any negative value): no term */
    fsp_real hold_radius;    /* pinned parameters: see above; 0: FSP_FIT_HOLD_DEFAULT;
                              * negative: correct every sample */
    int coarse;              /* the first round's coarse stage: 0 where the grid is large
                              * enough (see above); negative: never */
    fsp_real (*uw_out)[2];   /* NULL, or rows * cols (u, w) pairs (r * cols + c) that get,
                              * on success only, the parameters the returned mask was
                              * fitted at: the corrected ones after the last correction
                              * round (held and invalid samples keep the given ones) */
    fsp_fit_round_fn round_fn; /* NULL, or called after every round (see above) */
    void *round_user;          /* round_fn's first argument */
    fsp_real floor_coverage;   /* auto's floor (see above): 0: FSP_FIT_FLOOR_COVERAGE;
                                * negative: no floor; at most 1 */
} fsp_fit_desc;

/* Error figures in the scan's units, over the valid samples (weight > 0). */
typedef struct fsp_fit_errors {
    fsp_real rms, max;                 /* |S(u_i, w_i) - D_i| at the assigned parameters */
    fsp_real rms_closest, max_closest; /* distance to the closest surface point */
} fsp_fit_errors;

typedef struct fsp_fit_report {
    int points;                        /* samples used */
    fsp_fit_path path;                 /* the path taken (the first solve) */
    fsp_fit_errors errors;             /* of the returned mask */
    int corrections;                   /* rounds done */
    int coarse_rounds;                 /* rounds of the first round's coarse stage (0: none) */
    /* What the data decided, in the solve that gave the returned mask (see above): */
    fsp_real smooth;                   /* λ used: 0 for the plain least-squares fit */
    int undetermined;                  /* control points the data alone do not decide */
    fsp_real min_pivot;                /* the smallest pivot of CᵀWC over its mean diagonal */
    /* 1 when the fit before correction holds fewer valid samples than control points or
     * more than FSP_FIT_AUTO_MAX_UNDETERMINED undetermined ones: auto refuses such a fit;
     * with an explicit λ it is done and this says so. */
    int auto_refuses;
    /* round[0] is the fit before any correction, round[k] after k corrections. */
    fsp_fit_errors round[FSP_FIT_MAX_CORRECTIONS + 1];
    /* The floor (see above), in the solve that gave the returned mask: */
    int floored;                       /* control points of coverage below FSP_FIT_FLOOR_COVERAGE
                                        * (auto only; 0 for an explicit λ or none) */
    fsp_real min_coverage;             /* the smallest coverage of a control point's support */
} fsp_fit_report;

/* Scratch bytes fsp_fit_grid needs for a grid of scan->rows x scan->cols. */
size_t fsp_fit_workspace_size(const fsp_scan *scan);

/* Fits the control points (x y z s t) of `mask` to the valid samples of `scan` with the
 * parameters `params` (made for this grid). Trims and texture of `mask` are kept.
 * `work` must hold fsp_fit_workspace_size(scan) bytes, 8-byte aligned. `desc` and
 * `report` may be NULL. Returns FSP_OK; with auto smoothing FSP_E_TOO_FEW_POINTS when the
 * data decide too little (see above; diag field "points" or "cp"); without the smoothness
 * term FSP_E_TOO_FEW_POINTS when a knot span holds no data (diag names the span) and
 * FSP_E_SINGULAR when a control point is not determined by the data (diag names it; with
 * the term only for data that do not even fix a plane, as all samples on one line);
 * FSP_E_RANGE for bad weights or sizes; FSP_E_UNSUPPORTED for a forced separable path
 * that does not apply. On failure `mask` is left as it was. */
fsp_result fsp_fit_grid(fsp_mask *mask, const fsp_scan *scan, const fsp_params *params,
                        const fsp_fit_desc *desc, void *work, size_t work_size,
                        fsp_fit_report *report, fsp_diag *diag);

/* The error figures of any mask against the valid samples of a scan, with the samples'
 * assigned parameters `params` as the starting points of the closest-point search. The
 * surface measured is the refined one, base plus overlays (fsp_mask_eval), when the mask
 * has overlays. */
void fsp_fit_errors_compute(fsp_fit_errors *errors, const fsp_mask *mask, const fsp_scan *scan,
                            const fsp_params *params, int skip_closest);

/* The closest point of the mask's surface (x y z; with overlays the refined surface of
 * fsp_mask_eval) to `p`, by damped Newton on (u, w) from (*u, *w), kept in the domain;
 * updates (*u, *w) and returns the distance. */
fsp_real fsp_fit_project(const fsp_mask *mask, const fsp_real p[3], fsp_real *u, fsp_real *w);

/* The same with `world`, fsp_refine_resolve's output for this mask (refine.h), so the
 * overlays' frames are not computed again at every step; NULL computes them as needed
 * (what fsp_fit_project does). Ignored for a mask without overlays. */
fsp_real fsp_fit_project_world(const fsp_mask *mask, const fsp_real *world, const fsp_real p[3],
                               fsp_real *u, fsp_real *w);

#endif
