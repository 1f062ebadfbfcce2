/* src/fit.c — least-squares fit of the 13 x 16 net: separable and general paths, error
 * figures, closest-point projection and parameter correction. */
#include <assert.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "facespline/fit.h"
#include "facespline/refine.h"
#include "facespline/solve.h"
#include "closest_int.h"
#include "text_int.h"

#define NU FSP_MASK_ROWS
#define NW FSP_MASK_COLS
#define K FSP_MASK_ORDER
#define DIM FSP_MASK_DIM
#define NCP FSP_MASK_CPS
#define SPANS_U (NU - K + 1)
#define SPANS_W (NW - K + 1)
/* Two control points share a sample when their rows and columns differ by less than K. */
#define BAND ((K - 1) * NW + (K - 1))
/* Unordered pairs of the K basis functions of a span. */
#define NPAIR (K * (K + 1) / 2)
/* Sums per knot cell of the general path: the NPAIR x NPAIR block values, then the
 * K*K x DIM right side. */
#define CELL_ACC (NPAIR * NPAIR + K * K * DIM)

/* How a solve chooses its smoothness term (fit.h). */
typedef enum smooth_mode { SMOOTH_NONE, SMOOTH_FIXED, SMOOTH_AUTO } smooth_mode;

typedef struct smoothing {
    smooth_mode mode;
    fsp_real lambda; /* SMOOTH_FIXED: λ; SMOOTH_AUTO: the λ where the data do not decide */
    fsp_real floor_cov; /* SMOOTH_AUTO: the floor's coverage (fit.h); 0: no floor */
} smoothing;

/* What one solve decided. */
typedef struct solve_info {
    fsp_real lambda;    /* λ used */
    int undetermined;   /* control points the data alone do not decide */
    int first;          /* the first of them (row * NW + col), -1 for none */
    fsp_real min_pivot; /* the smallest pivot over the mean diagonal */
    int floored;        /* control points the floor smoothed (fit.h) */
    fsp_real min_coverage; /* the smallest coverage of a control point's support */
} solve_info;

/* The workspace, carved from the caller's bytes. */
typedef struct work {
    fsp_real (*uw)[2];     /* current parameters, one pair per sample */
    fsp_real *band;        /* NCP x (BAND + 1) lower band of the normal matrix */
    fsp_real *band2;       /* a copy of it: the auto rule factorises it more than once */
    fsp_real *rhs;         /* NCP x DIM */
    fsp_real *t;           /* separable: rows x NW x DIM */
    fsp_real *nu, *nw;     /* separable: NU x NU and NW x NW normal matrices */
    fsp_real *y;           /* separable: NU x NW x DIM, then its transpose */
    fsp_real *ub, *wb;     /* separable: basis values per row (K) and column (K) */
    int *uspan, *wspan;    /* separable: spans per row and column */
    fsp_real *patch;       /* correction: SPANS_U x SPANS_W cells x 3 x K x K power coefficients */
    fsp_real *cellacc;     /* general: SPANS_U x SPANS_W cells x CELL_ACC sums */
    fsp_real (*mv)[2];     /* coarse stage: each sample's last move */
} work;

static size_t align8(size_t n)
{
    return (n + 7u) & ~(size_t)7u;
}

static size_t layout(work *w, unsigned char *base, int rows, int cols)
{
    size_t off = 0, n = (size_t)rows * (size_t)cols;
#define TAKE(field, type, count)                                   \
    do {                                                           \
        if (w)                                                     \
            w->field = (void *)(base + off);                       \
        off += align8(sizeof(type) * (size_t)(count));             \
    } while (0)
    TAKE(uw, fsp_real[2], n);
    TAKE(band, fsp_real, NCP * (BAND + 1));
    TAKE(band2, fsp_real, NCP * (BAND + 1));
    TAKE(rhs, fsp_real, NCP * DIM);
    TAKE(t, fsp_real, (size_t)rows * NW * DIM);
    TAKE(nu, fsp_real, NU * NU);
    TAKE(nw, fsp_real, NW * NW);
    TAKE(y, fsp_real, 2 * NU * NW * DIM);
    TAKE(ub, fsp_real, (size_t)rows * K);
    TAKE(wb, fsp_real, (size_t)cols * K);
    TAKE(uspan, int, rows);
    TAKE(wspan, int, cols);
    TAKE(patch, fsp_real, SPANS_U * SPANS_W * 3 * K * K);
    TAKE(cellacc, fsp_real, SPANS_U * SPANS_W * CELL_ACC);
    TAKE(mv, fsp_real[2], n);
#undef TAKE
    return off;
}

size_t fsp_fit_workspace_size(const fsp_scan *scan)
{
    return layout(NULL, NULL, scan->rows, scan->cols);
}

/* The five fitted values of sample (g, h): x y z and the texture coordinates. */
static void sample_data(const fsp_scan *scan, int g, int h, fsp_real d[DIM])
{
    int i = g * scan->cols + h;
    d[0] = scan->xyz[i][0];
    d[1] = scan->xyz[i][1];
    d[2] = scan->xyz[i][2];
    d[3] = (fsp_real)h / (fsp_real)(scan->cols - 1);
    d[4] = (fsp_real)g / (fsp_real)(scan->rows - 1);
}

static fsp_result span_fail(fsp_diag *diag, char dir, int span)
{
    return fspi_diag_index(diag, span,
                           fspi_diag_fail(diag, FSP_E_TOO_FEW_POINTS, 0, dir == 'u' ? "u span" : "w span",
                                          "the %c knot span [%d, %d) holds no data points", dir,
                                          span, span + 1));
}

static fsp_result pivot_fail(fsp_diag *diag, int pivot, int cols_of_pivot)
{
    if (cols_of_pivot == 0)
        return fspi_diag_index(diag, pivot,
                               fspi_diag_fail(diag, FSP_E_SINGULAR, 0, "cp",
                                              "control point (%d, %d) is not determined by the data (pivot %d)",
                                              pivot / NW, pivot % NW, pivot));
    return fspi_diag_index(diag, pivot,
                           fspi_diag_fail(diag, FSP_E_SINGULAR, 0,
                                          cols_of_pivot == 'u' ? "cp row" : "cp column",
                                          "control %s %d is not determined by the data",
                                          cols_of_pivot == 'u' ? "row" : "column", pivot));
}

/* The basis on each knot span of the mask as cubic polynomials in (t - span start): the
 * mask's knots are the integers, so the span of t is floor(t) and the basis needs no
 * division — the general path evaluates two bases per sample. */
typedef struct span_poly {
    fsp_real u[SPANS_U][K][K], w[SPANS_W][K][K]; /* [span][basis][power] */
} span_poly;

static void poly_axis(fsp_real (*c)[K][K], const fsp_real *knots, int n, int spans)
{
    int s, j, k;
    for (s = 0; s < spans; s++) {
        fsp_real d[K * K];
        fsp_bspline_basis(knots, K, s + K - 1, (fsp_real)s, K - 1, d);
        for (j = 0; j < K; j++) {
            fsp_real fact = 1.0;
            for (k = 0; k < K; k++) {
                if (k > 0)
                    fact *= (fsp_real)k;
                c[s][j][k] = d[k * K + j] / fact;
            }
        }
    }
    (void)n;
}

static inline void poly_basis(const fsp_real (*c)[K][K], int spans, fsp_real t, int *span, fsp_real b[K])
{
    int s = t > 0 ? (int)t : 0, j;
    fsp_real x;
    if (s > spans - 1)
        s = spans - 1;
    x = t - (fsp_real)s;
    for (j = 0; j < K; j++)
        b[j] = ((c[s][j][3] * x + c[s][j][2]) * x + c[s][j][1]) * x + c[s][j][0];
    *span = s + K - 1;
}

/* The same with the first and second derivatives: b[d][j] is the d-th derivative. */
static void poly_basis_d2(const fsp_real (*c)[K][K], int spans, fsp_real t, int *span,
                          fsp_real b[3][K])
{
    int s = t > 0 ? (int)t : 0, j;
    fsp_real x;
    if (s > spans - 1)
        s = spans - 1;
    x = t - (fsp_real)s;
    for (j = 0; j < K; j++) {
        const fsp_real *q = c[s][j];
        b[0][j] = ((q[3] * x + q[2]) * x + q[1]) * x + q[0];
        b[1][j] = (3 * q[3] * x + 2 * q[2]) * x + q[1];
        b[2][j] = 6 * q[3] * x + 2 * q[2];
    }
    *span = s + K - 1;
}

static void poly_init(span_poly *poly)
{
    poly_axis(poly->u, fsp_mask_knots_u(), NU, SPANS_U);
    poly_axis(poly->w, fsp_mask_knots_w(), NW, SPANS_W);
}

/* x y z of the surface of `cp` (NCP x DIM) at (u, w): out[0] the point and, when
 * `second`, out[1..5] the partials u, w, uu, uw, ww. */
static void eval_xyz(const fsp_real *cp, const span_poly *poly, fsp_real u, fsp_real w,
                     int second, fsp_real out[6][3])
{
    fsp_real bu[3][K], bw[3][K];
    int su, sw, a, b, k, nd = second ? 3 : 1;
    poly_basis_d2((const fsp_real(*)[K][K])poly->u, SPANS_U, u, &su, bu);
    poly_basis_d2((const fsp_real(*)[K][K])poly->w, SPANS_W, w, &sw, bw);
    memset(out, 0, sizeof(fsp_real) * 3 * (second ? 6 : 1));
    for (a = 0; a < K; a++) {
        const fsp_real *row = cp + ((size_t)(su - K + 1 + a) * NW + (size_t)(sw - K + 1)) * DIM;
        fsp_real r[3][3] = { { 0, 0, 0 }, { 0, 0, 0 }, { 0, 0, 0 } };
        int d;
        for (b = 0; b < K; b++)
            for (d = 0; d < nd; d++)
                for (k = 0; k < 3; k++)
                    r[d][k] += bw[d][b] * row[b * DIM + k];
        for (k = 0; k < 3; k++) {
            out[0][k] += bu[0][a] * r[0][k];
            if (second) {
                out[1][k] += bu[1][a] * r[0][k];
                out[2][k] += bu[0][a] * r[1][k];
                out[3][k] += bu[2][a] * r[0][k];
                out[4][k] += bu[1][a] * r[1][k];
                out[5][k] += bu[0][a] * r[2][k];
            }
        }
    }
}

/* ---- the smoothness term (fit.h) ---- */

/* Adds scale * a aᵀ of one stencil to the lower band (when band is not NULL); returns |a|². */
static fsp_real add_stencil(fsp_real *band, fsp_real scale, const int *idx, const fsp_real *a, int n)
{
    fsp_real sq = 0;
    int p, q;
    for (p = 0; p < n; p++) {
        sq += a[p] * a[p];
        if (band && scale != 0)
            for (q = 0; q < n; q++)
                if (idx[q] <= idx[p])
                    band[FSP_BAND_INDEX(idx[p], idx[q], BAND)] += scale * a[p] * a[q];
    }
    return sq;
}

/* Adds scale * S to the band (band may be NULL) and returns tr(S); with `pw` (one weight
 * per control point) each stencil counts with the largest weight of its control points,
 * and stencils of weight 0 are left out (the floor, fit.h). */
static fsp_real penalty_weighted(fsp_real *band, fsp_real scale, const fsp_real *pw);

static fsp_real penalty(fsp_real *band, fsp_real scale)
{
    return penalty_weighted(band, scale, NULL);
}

static fsp_real stencil_weight(const fsp_real *pw, const int *idx, int n)
{
    fsp_real mx = 0;
    int p;
    if (!pw)
        return 1;
    for (p = 0; p < n; p++)
        if (pw[idx[p]] > mx)
            mx = pw[idx[p]];
    return mx;
}

static fsp_real penalty_weighted(fsp_real *band, fsp_real scale, const fsp_real *pw)
{
    const fsp_real *ku = fsp_mask_knots_u(), *kw = fsp_mask_knots_w();
    fsp_real gu[NU], gw[NW], tr = 0;
    int r, c;
    for (r = 0; r < NU; r++)
        gu[r] = fsp_bspline_greville(ku, K, r);
    for (c = 0; c < NW; c++)
        gw[c] = fsp_bspline_greville(kw, K, c);
    for (c = 0; c < NW; c++)
        for (r = 1; r < NU - 1; r++) {
            fsp_real h0 = gu[r] - gu[r - 1], h1 = gu[r + 1] - gu[r], f = 2 / (h0 + h1);
            int idx[3];
            fsp_real a[3];
            idx[0] = (r - 1) * NW + c, idx[1] = r * NW + c, idx[2] = (r + 1) * NW + c;
            a[0] = f / h0, a[1] = -f * (1 / h0 + 1 / h1), a[2] = f / h1;
            tr += add_stencil(band, scale * stencil_weight(pw, idx, 3), idx, a, 3);
        }
    for (r = 0; r < NU; r++)
        for (c = 1; c < NW - 1; c++) {
            fsp_real h0 = gw[c] - gw[c - 1], h1 = gw[c + 1] - gw[c], f = 2 / (h0 + h1);
            int idx[3];
            fsp_real a[3];
            idx[0] = r * NW + c - 1, idx[1] = r * NW + c, idx[2] = r * NW + c + 1;
            a[0] = f / h0, a[1] = -f * (1 / h0 + 1 / h1), a[2] = f / h1;
            tr += add_stencil(band, scale * stencil_weight(pw, idx, 3), idx, a, 3);
        }
    for (r = 0; r < NU - 1; r++)
        for (c = 0; c < NW - 1; c++) {
            fsp_real f = sqrt(2.0) / ((gu[r + 1] - gu[r]) * (gw[c + 1] - gw[c]));
            int idx[4];
            fsp_real a[4];
            idx[0] = r * NW + c, idx[1] = r * NW + c + 1, idx[2] = (r + 1) * NW + c,
            idx[3] = (r + 1) * NW + c + 1;
            a[0] = f, a[1] = -f, a[2] = -f, a[3] = f;
            tr += add_stencil(band, scale * stencil_weight(pw, idx, 4), idx, a, 4);
        }
    return tr;
}

/* The Cholesky factorisation of the n x n band `ab` (half-bandwidth bw, FSP_BAND_INDEX
 * layout; overwritten) in which every pivot at most `floor` is dropped: that row and
 * column of the factor become 0, so every later pivot is that of the matrix without the
 * dropped indices (fit.h, "Which control points the data decide"). Returns how many were
 * dropped; *first is the first of them (-1: none), *min the smallest pivot, and piv[i]
 * (when piv is not NULL) pivot i. */
static int band_pivots(fsp_real *ab, int n, int bw, fsp_real floor, fsp_real *piv, int *first,
                       fsp_real *min)
{
    int i, j, k, dropped = 0;
    *first = -1;
    *min = HUGE_VAL;
    for (i = 0; i < n; i++) {
        int j0 = i - bw < 0 ? 0 : i - bw;
        fsp_real *ri = ab + (size_t)i * (size_t)bw + (size_t)bw; /* ri[j] = A[i][j] */
        for (j = j0; j <= i; j++) {
            const fsp_real *rj = ab + (size_t)j * (size_t)bw + (size_t)bw;
            fsp_real s = ri[j];
            for (k = (j - bw > j0 ? j - bw : j0); k < j; k++)
                s -= ri[k] * rj[k];
            if (j < i) {
                ri[j] = rj[j] > 0 ? s / rj[j] : 0;
                continue;
            }
            if (piv)
                piv[i] = s;
            if (s < *min)
                *min = s;
            if (s > floor && s > 0) {
                ri[i] = sqrt(s);
            } else {
                ri[i] = 0;
                if (dropped++ == 0)
                    *first = i;
            }
        }
    }
    return dropped;
}

static void band_trace(const fsp_real *band, fsp_real *trace)
{
    int i;
    *trace = 0;
    for (i = 0; i < NCP; i++)
        *trace += band[FSP_BAND_INDEX(i, i, BAND)];
}

/* ∫ B_j² over the domain for each basis function j of one axis, exactly, from the span
 * polynomials (the basis of span s is j = s .. s + K - 1). */
static void basis_square_integrals(const fsp_real (*c)[K][K], int spans, fsp_real *out, int n)
{
    int s, j, k, l;
    for (j = 0; j < n; j++)
        out[j] = 0;
    for (s = 0; s < spans; s++)
        for (j = 0; j < K; j++)
            for (k = 0; k < K; k++)
                for (l = 0; l < K; l++)
                    out[s + j] += c[s][j][k] * c[s][j][l] / (fsp_real)(k + l + 1);
}

/* The floor's weights (fit.h): from the diagonal `dg` of A (NCP values, trace `trd`), the
 * coverage of each control point's support, A[i][i] / tr(A) against the same share for
 * samples spread evenly over the domain, ∫B_r² ∫B_c² / (Σ∫B_u² Σ∫B_w²); weight
 * (1 - coverage / FSP_FIT_FLOOR_COVERAGE) below it, else 0. Returns how many weights are
 * not 0; *min_cov is the smallest coverage. */
static int floor_weights(const fsp_real *dg, fsp_real trd, fsp_real cov0, fsp_real pw[NCP],
                         fsp_real *min_cov)
{
    span_poly poly;
    fsp_real iu[NU], iw[NW], su = 0, sw = 0;
    int i, n = 0;
    poly_init(&poly);
    basis_square_integrals((const fsp_real(*)[K][K])poly.u, SPANS_U, iu, NU);
    basis_square_integrals((const fsp_real(*)[K][K])poly.w, SPANS_W, iw, NW);
    for (i = 0; i < NU; i++)
        su += iu[i];
    for (i = 0; i < NW; i++)
        sw += iw[i];
    *min_cov = HUGE_VAL;
    for (i = 0; i < NCP; i++) {
        fsp_real cov = trd > 0 ? dg[i] * su * sw / (trd * iu[i / NW] * iw[i % NW]) : 0;
        if (cov < *min_cov)
            *min_cov = cov;
        pw[i] = cov < cov0 ? 1 - cov / cov0 : 0;
        n += pw[i] > 0;
    }
    return n;
}

/* Solves the assembled band (A = CᵀWC and its right side) into `out` with the smoothness
 * `sm` (fit.h): auto and none first try the plain factorisation with the auto rule's
 * floor as tolerance, which, when it succeeds, has decided every control point at the
 * cost of the solve; otherwise (and always for a fixed λ) the pivots are counted on a
 * copy (unless `decided` says the caller knows every control point is decided), and
 * λ σ S is added for auto and a fixed λ. */
static fsp_result solve_band(fsp_real out[NCP * DIM], const work *wk, smoothing sm, int decided,
                             fsp_real tol, solve_info *info, fsp_diag *diag)
{
    const size_t bytes = sizeof(fsp_real) * NCP * (BAND + 1);
    fsp_real trd, floor, dmax = 0, lambda = 0, dg[NCP], pw[NCP];
    int i, pivot = -1, floored;
    fsp_result r;
    band_trace(wk->band, &trd);
    floor = FSP_FIT_AUTO_PIVOT * trd / NCP;
    for (i = 0; i < NCP; i++) {
        dg[i] = wk->band[FSP_BAND_INDEX(i, i, BAND)];
        if (dg[i] > dmax)
            dmax = dg[i];
    }
    info->lambda = 0;
    info->undetermined = 0;
    info->first = -1;
    floored = floor_weights(dg, trd, sm.mode == SMOOTH_AUTO ? sm.floor_cov : 0, pw, &info->min_coverage);
    info->floored = floored;
    if (!decided)
        info->min_pivot = 0;
    memcpy(wk->band2, wk->band, bytes);
    if (sm.mode != SMOOTH_FIXED && !floored && dmax > 0 &&
        fsp_solve_cholesky_banded(wk->band, NCP, BAND, wk->rhs, DIM, floor / dmax, &pivot, NULL) == FSP_OK) {
        fsp_real mn = HUGE_VAL;
        for (i = 0; i < NCP; i++) {
            fsp_real l = wk->band[FSP_BAND_INDEX(i, i, BAND)];
            if (l * l < mn)
                mn = l * l;
        }
        info->min_pivot = mn / (trd / NCP);
        memcpy(out, wk->rhs, sizeof(fsp_real) * NCP * DIM);
        return FSP_OK;
    }
    memcpy(wk->band, wk->band2, bytes);
    if (!decided) {
        fsp_real mn;
        info->undetermined = band_pivots(wk->band2, NCP, BAND, floor, NULL, &info->first, &mn);
        info->min_pivot = trd > 0 ? mn / (trd / NCP) : 0;
    }
    if (sm.mode == SMOOTH_FIXED || (sm.mode == SMOOTH_AUTO && info->undetermined > 0) ||
        (sm.mode == SMOOTH_AUTO && !floored))
        lambda = sm.lambda;
    if (lambda > 0)
        penalty(wk->band, lambda * trd / penalty(NULL, 0));
    if (floored)
        penalty_weighted(wk->band, FSP_FIT_FLOOR_LAMBDA * trd / penalty(NULL, 0), pw);
    r = fsp_solve_cholesky_banded(wk->band, NCP, BAND, wk->rhs, DIM, tol, &pivot, NULL);
    if (r != FSP_OK)
        return pivot_fail(diag, pivot, 0);
    info->lambda = lambda;
    memcpy(out, wk->rhs, sizeof(fsp_real) * NCP * DIM);
    return FSP_OK;
}

/* ---- general path: banded normal equations ---- */

/* The 16 x 16 normal block of a knot cell is Σ wt (bu ⊗ bw)(bu ⊗ bw)ᵀ, whose entry
 * ((a, b), (c, d)) is Σ wt bu_a bu_c bw_b bw_d: only the 10 x 10 values
 * M[pair(a, c)][pair(b, d)] over unordered pairs are distinct, so a sample costs 100
 * multiply-adds instead of 256. */
static const unsigned char pair_index[K][K] = {
    { 0, 1, 2, 3 }, { 1, 4, 5, 6 }, { 2, 5, 7, 8 }, { 3, 6, 8, 9 }
};

/* acc[0..9] += f q[0..9], written out: straight-line code the compiler vectorises without
 * a loop around it (the loops of ten cost as much again in their control). */
static inline void axpy10(fsp_real *restrict acc, fsp_real f, const fsp_real *restrict q)
{
    acc[0] += f * q[0];
    acc[1] += f * q[1];
    acc[2] += f * q[2];
    acc[3] += f * q[3];
    acc[4] += f * q[4];
    acc[5] += f * q[5];
    acc[6] += f * q[6];
    acc[7] += f * q[7];
    acc[8] += f * q[8];
    acc[9] += f * q[9];
}

/* The NPAIR products f b_a b_c, a <= c, in pair_index order, written out (as loops
 * they cost as much as the sums they feed). */
static inline void pairs(fsp_real *restrict p, fsp_real f, const fsp_real *restrict b)
{
    fsp_real f0 = f * b[0], f1 = f * b[1], f2 = f * b[2], f3 = f * b[3];
    p[0] = f0 * b[0];
    p[1] = f0 * b[1];
    p[2] = f0 * b[2];
    p[3] = f0 * b[3];
    p[4] = f1 * b[1];
    p[5] = f1 * b[2];
    p[6] = f1 * b[3];
    p[7] = f2 * b[2];
    p[8] = f2 * b[3];
    p[9] = f3 * b[3];
}

/* Adds a cell's block and its 16 x DIM right side into the band. */
static void flush_cell(const work *wk, int base, const fsp_real *acc)
{
    const fsp_real(*m)[NPAIR] = (const fsp_real(*)[NPAIR])acc;
    const fsp_real(*lrhs)[DIM] = (const fsp_real(*)[DIM])(acc + NPAIR * NPAIR);
    int p, q, k;
    for (p = 0; p < K * K; p++) {
        int ip = base + (p / K) * NW + p % K;
        fsp_real *row = wk->band + (size_t)ip * (BAND + 1) + BAND - ip;
        for (q = 0; q <= p; q++)
            row[base + (q / K) * NW + q % K] += m[pair_index[p / K][q / K]][pair_index[p % K][q % K]];
        for (k = 0; k < DIM; k++)
            wk->rhs[ip * DIM + k] += lrhs[p][k];
    }
}

/* The fit to the samples of every `step`-th row and column (step 1: all of them). */
static fsp_result fit_general(fsp_real out[NCP * DIM], const fsp_scan *scan, const work *wk,
                              const float *weights, smoothing sm, fsp_real tol, int step,
                              int *points, solve_info *info, fsp_diag *diag)
{
    int ucount[SPANS_U] = { 0 }, wcount[SPANS_W] = { 0 };
    span_poly poly;
    int g, h, k, used = 0;
    fsp_result r;
    /* Samples of one knot cell touch the same 16 control points: accumulate each cell's
     * sums apart and add them to the band at the end. */
    memset(wk->cellacc, 0, sizeof(fsp_real) * SPANS_U * SPANS_W * CELL_ACC);
    poly_init(&poly);
    for (g = 0; g < scan->rows; g += step)
        for (h = 0; h < scan->cols; h += step) {
            int i = g * scan->cols + h, su, sw, a, b;
            fsp_real bu[K], bw[K], pu[NPAIR], pw[NPAIR], e[K * DIM], d[DIM], *acc;
            fsp_real(*m)[NPAIR], (*lrhs)[DIM];
            fsp_real wt = weights ? (fsp_real)weights[i] : 1.0;
            if (!scan->valid[i] || !(wt > 0.0))
                continue;
            poly_basis((const fsp_real(*)[K][K])poly.u, SPANS_U, wk->uw[i][0], &su, bu);
            poly_basis((const fsp_real(*)[K][K])poly.w, SPANS_W, wk->uw[i][1], &sw, bw);
            ucount[su - K + 1]++;
            wcount[sw - K + 1]++;
            acc = wk->cellacc + (size_t)((su - K + 1) * SPANS_W + (sw - K + 1)) * CELL_ACC;
            m = (fsp_real(*)[NPAIR])acc;
            lrhs = (fsp_real(*)[DIM])(acc + NPAIR * NPAIR);
            sample_data(scan, g, h, d);
            pairs(pu, wt, bu);
            pairs(pw, 1.0, bw);
            for (a = 0; a < NPAIR; a++)
                axpy10(m[a], pu[a], pw);
            /* the right side, row a of the cell: (wt bu_a) times e = bw ⊗ d, contiguous */
            for (b = 0; b < K; b++) {
                e[b * DIM + 0] = bw[b] * d[0];
                e[b * DIM + 1] = bw[b] * d[1];
                e[b * DIM + 2] = bw[b] * d[2];
                e[b * DIM + 3] = bw[b] * d[3];
                e[b * DIM + 4] = bw[b] * d[4];
            }
            for (a = 0; a < K; a++) {
                axpy10(&lrhs[a * K][0], wt * bu[a], e);
                axpy10(&lrhs[a * K][0] + 10, wt * bu[a], e + 10);
            }
            used++;
        }
    memset(wk->band, 0, sizeof(fsp_real) * NCP * (BAND + 1));
    memset(wk->rhs, 0, sizeof(fsp_real) * NCP * DIM);
    for (g = 0; g < SPANS_U; g++)
        for (h = 0; h < SPANS_W; h++)
            flush_cell(wk, g * NW + h, wk->cellacc + (size_t)(g * SPANS_W + h) * CELL_ACC);
    for (k = 0; k < SPANS_U && sm.mode == SMOOTH_NONE; k++)
        if (!ucount[k])
            return span_fail(diag, 'u', k);
    for (k = 0; k < SPANS_W && sm.mode == SMOOTH_NONE; k++)
        if (!wcount[k])
            return span_fail(diag, 'w', k);
    if (used == 0)
        return fspi_diag_fail(diag, FSP_E_TOO_FEW_POINTS, 0, "points", "the grid holds no valid sample");
    r = solve_band(out, wk, sm, 0, tol, info, diag);
    if (r != FSP_OK)
        return r;
    *points = used;
    return FSP_OK;
}

/* ---- separable path: C = Bu ⊗ Bw ---- */

/* The band of Nu ⊗ Nw, from the two small matrices (Nu ⊗ Nw + λ σ S does not split). */
static void kron_band(const work *wk)
{
    int i, j;
    for (i = 0; i < NCP; i++) {
        int ra = i / NW, ca = i % NW;
        fsp_real *row = wk->band + (size_t)i * (BAND + 1);
        for (j = 0; j <= BAND; j++) {
            int jj = i - BAND + j, rb = jj / NW, cb = jj % NW;
            row[j] = jj >= 0 && ra - rb < K && (ca - cb < K && cb - ca < K)
                         ? wk->nu[ra * NU + rb] * wk->nw[ca * NW + cb]
                         : 0.0;
        }
    }
}

/* The pivots of the n x n matrix `m` (half-bandwidth K - 1, dense row-major), none dropped;
 * returns its trace. */
static fsp_real small_pivots(const fsp_real *m, int n, fsp_real *piv)
{
    fsp_real b[NW * K], tr = 0, mn;
    int i, j, first;
    for (i = 0; i < n; i++) {
        tr += m[i * n + i];
        for (j = i - K + 1; j <= i; j++)
            b[FSP_BAND_INDEX(i, j, K - 1)] = j >= 0 ? m[i * n + j] : 0.0;
    }
    band_pivots(b, n, K - 1, 0, piv, &first, &mn);
    return tr;
}

static fsp_result fit_separable(fsp_real out[NCP * DIM], const fsp_scan *scan,
                                const fsp_params *params, const work *wk, smoothing sm,
                                fsp_real tol, int *points, solve_info *info, fsp_diag *diag)
{
    const fsp_real *ku = fsp_mask_knots_u(), *kw = fsp_mask_knots_w();
    int rows = scan->rows, cols = scan->cols, g, h, a, b, c, k, pivot = -1;
    int ucount[SPANS_U] = { 0 }, wcount[SPANS_W] = { 0 };
    fsp_real *t = wk->t, *y = wk->y, *yt = wk->y + NU * NW * DIM;
    fsp_real pu[NU], pw[NW], mean, kmin = HUGE_VAL;
    int decided = 1, floored;
    fsp_result r;

    for (g = 0; g < rows; g++) {
        wk->uspan[g] = fsp_bspline_span(ku, NU, K, params->u_row[g]);
        fsp_bspline_basis(ku, K, wk->uspan[g], params->u_row[g], 0, wk->ub + g * K);
        ucount[wk->uspan[g] - K + 1]++;
    }
    for (h = 0; h < cols; h++) {
        wk->wspan[h] = fsp_bspline_span(kw, NW, K, params->w_col[h]);
        fsp_bspline_basis(kw, K, wk->wspan[h], params->w_col[h], 0, wk->wb + h * K);
        wcount[wk->wspan[h] - K + 1]++;
    }
    for (k = 0; k < SPANS_U && sm.mode == SMOOTH_NONE; k++)
        if (!ucount[k])
            return span_fail(diag, 'u', k);
    for (k = 0; k < SPANS_W && sm.mode == SMOOTH_NONE; k++)
        if (!wcount[k])
            return span_fail(diag, 'w', k);

    /* T = D Bw, row by row: T[g][c] = sum_h Bw[h][c] D[g][h]. */
    memset(t, 0, sizeof(fsp_real) * (size_t)rows * NW * DIM);
    for (g = 0; g < rows; g++) {
        fsp_real *tg = t + (size_t)g * NW * DIM, tv = (fsp_real)g / (fsp_real)(rows - 1);
        const fsp_real(*xyz)[3] = (const fsp_real(*)[3])scan->xyz[g * cols];
        for (h = 0; h < cols; h++) {
            const fsp_real *bw = wk->wb + h * K;
            fsp_real x = xyz[h][0], yv = xyz[h][1], z = xyz[h][2];
            fsp_real s = (fsp_real)h / (fsp_real)(cols - 1);
            fsp_real *dst = tg + (wk->wspan[h] - K + 1) * DIM;
            for (b = 0; b < K; b++, dst += DIM) {
                dst[0] += bw[b] * x;
                dst[1] += bw[b] * yv;
                dst[2] += bw[b] * z;
                dst[3] += bw[b] * s;
                dst[4] += bw[b] * tv;
            }
        }
    }
    /* Y = Buᵀ T; the normal matrices BuᵀBu and BwᵀBw. */
    memset(y, 0, sizeof(fsp_real) * NU * NW * DIM);
    memset(wk->nu, 0, sizeof(fsp_real) * NU * NU);
    memset(wk->nw, 0, sizeof(fsp_real) * NW * NW);
    for (g = 0; g < rows; g++) {
        const fsp_real *ub = wk->ub + g * K, *tg = t + (size_t)g * NW * DIM;
        int r0 = wk->uspan[g] - K + 1;
        for (a = 0; a < K; a++) {
            fsp_real *yr = y + (size_t)(r0 + a) * NW * DIM;
            for (c = 0; c < NW * DIM; c++)
                yr[c] += ub[a] * tg[c];
            for (b = 0; b < K; b++)
                wk->nu[(r0 + a) * NU + r0 + b] += ub[a] * ub[b];
        }
    }
    for (h = 0; h < cols; h++) {
        const fsp_real *bw = wk->wb + h * K;
        int c0 = wk->wspan[h] - K + 1;
        for (a = 0; a < K; a++)
            for (b = 0; b < K; b++)
                wk->nw[(c0 + a) * NW + c0 + b] += bw[a] * bw[b];
    }
    /* The auto rule on Nu ⊗ Nw: its pivot (a, c) is pu[a] pw[c] while none is dropped. */
    mean = small_pivots(wk->nu, NU, pu) * small_pivots(wk->nw, NW, pw) / NCP;
    for (a = 0; a < NU; a++)
        for (c = 0; c < NW; c++) {
            fsp_real p = pu[a] > 0 && pw[c] > 0 ? pu[a] * pw[c] : 0;
            if (!(p > FSP_FIT_AUTO_PIVOT * mean))
                decided = 0;
            if (p < kmin)
                kmin = p;
        }
    info->lambda = 0;
    info->undetermined = 0;
    info->first = -1;
    info->min_pivot = mean > 0 ? kmin / mean : 0;
    info->floored = 0;
    {   /* the floor's coverage from the diagonal of Nu ⊗ Nw */
        fsp_real dg[NCP], fw[NCP], trd = 0;
        for (a = 0; a < NU; a++)
            for (c = 0; c < NW; c++)
                trd += dg[a * NW + c] = wk->nu[a * NU + a] * wk->nw[c * NW + c];
        floored = floor_weights(dg, trd, sm.mode == SMOOTH_AUTO ? sm.floor_cov : 0, fw, &info->min_coverage);
    }
    *points = rows * cols;
    if (sm.mode == SMOOTH_FIXED || (sm.mode == SMOOTH_AUTO && (!decided || floored))) {
        kron_band(wk);
        memcpy(wk->rhs, y, sizeof(fsp_real) * NCP * DIM);
        return solve_band(out, wk, sm, decided, tol, info, diag);
    }
    if (!decided) {
        /* no term: the count as on the band, then the plain separable solve */
        fsp_real mn, trd;
        kron_band(wk);
        band_trace(wk->band, &trd);
        info->undetermined = band_pivots(wk->band, NCP, BAND, FSP_FIT_AUTO_PIVOT * trd / NCP, NULL,
                                         &info->first, &mn);
    }
    /* X = Nu⁻¹ Y (13 x 80), then P = X Nw⁻¹: solve Nw Pᵀ = Xᵀ. */
    r = fsp_solve_cholesky(wk->nu, NU, y, NW * DIM, tol, &pivot, NULL);
    if (r != FSP_OK)
        return pivot_fail(diag, pivot, 'u');
    for (a = 0; a < NU; a++)
        for (c = 0; c < NW; c++)
            for (k = 0; k < DIM; k++)
                yt[(c * NU + a) * DIM + k] = y[(a * NW + c) * DIM + k];
    r = fsp_solve_cholesky(wk->nw, NW, yt, NU * DIM, tol, &pivot, NULL);
    if (r != FSP_OK)
        return pivot_fail(diag, pivot, 'w');
    for (a = 0; a < NU; a++)
        for (c = 0; c < NW; c++)
            for (k = 0; k < DIM; k++)
                out[(a * NW + c) * DIM + k] = yt[(c * NU + a) * DIM + k];
    return FSP_OK;
}

/* ---- projection and errors ---- */

static fsp_real dot3(const fsp_real *a, const fsp_real *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static fsp_real clampr(fsp_real v, fsp_real lo, fsp_real hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

/* The surface the error figures and fsp_fit_project measure: the base net of `cp` plus,
 * when `mask` is not NULL, the overlays' offsets (`world` as fsp_refine_offset takes it).
 * Without overlays it is eval_xyz bit for bit. */
typedef struct refined {
    const fsp_real *cp;
    span_poly poly;
    const fsp_mask *mask;  /* NULL: no overlays */
    const fsp_real *world; /* fsp_refine_resolve's output, or NULL */
} refined;

static void refined_init(refined *sf, const fsp_mask *mask, const fsp_real *world)
{
    sf->cp = &mask->cp[0][0][0];
    poly_init(&sf->poly);
    sf->mask = mask->noverlays > 0 ? mask : NULL;
    sf->world = world;
}

/* x y z at (u, w) and, when `second`, the partials u, w, uu, uw, ww (eval_xyz's layout). */
static void refined_eval(const refined *sf, fsp_real u, fsp_real w, int second, fsp_real out[6][3])
{
    fsp_real off[6][3];
    int d, k;
    eval_xyz(sf->cp, &sf->poly, u, w, second, out);
    if (!sf->mask)
        return;
    fsp_refine_offset(sf->mask, sf->world, u, w, off);
    for (d = 0; d < (second ? 6 : 1); d++)
        for (k = 0; k < 3; k++)
            out[d][k] += off[d][k];
}

fsp_real fspi_closest_newton(fspi_surface_eval eval, const void *ctx, const fsp_real p[3],
                             fsp_real umax, fsp_real wmax, fsp_real *u, fsp_real *w)
{
    fsp_real uu = clampr(*u, 0, umax), ww = clampr(*w, 0, wmax);
    fsp_real s[6][3], e[3], f;
    int it, k;
    eval(ctx, uu, ww, 1, s);
    for (k = 0; k < 3; k++)
        e[k] = s[0][k] - p[k];
    f = dot3(e, e);
    for (it = 0; it < 20; it++) {
        const fsp_real *du = s[1], *dw = s[2];
        fsp_real gu = dot3(du, e), gw = dot3(dw, e);
        fsp_real a = dot3(du, du) + dot3(s[3], e), b = dot3(du, dw) + dot3(s[4], e),
                 c = dot3(dw, dw) + dot3(s[5], e), det = a * c - b * b, su, sw, step = 1.0;
        int tries;
        if (!(a > 0 && det > 1e-14 * (a * c + 1e-300))) {
            /* Not positive definite: Gauss–Newton drops the second-order terms. */
            a = dot3(du, du);
            b = dot3(du, dw);
            c = dot3(dw, dw);
            det = a * c - b * b;
            if (!(det > 0))
                break;
        }
        su = -(c * gu - b * gw) / det;
        sw = -(a * gw - b * gu) / det;
        if (fabs(su) + fabs(sw) < 1e-13)
            break; /* converged: the whole step moves it less than the test below */
        for (tries = 0; tries < 12; tries++, step *= 0.5) {
            fsp_real nu = clampr(uu + step * su, 0, umax);
            fsp_real nw = clampr(ww + step * sw, 0, wmax), ne[3], nf, np[6][3];
            eval(ctx, nu, nw, 0, np);
            for (k = 0; k < 3; k++)
                ne[k] = np[0][k] - p[k];
            nf = dot3(ne, ne);
            if (nf < f) {
                fsp_real moved = fabs(nu - uu) + fabs(nw - ww);
                uu = nu;
                ww = nw;
                f = nf;
                if (moved < 1e-13)
                    tries = -1; /* converged */
                break;
            }
        }
        if (tries == 12 || tries == -1)
            break;
        eval(ctx, uu, ww, 1, s);
        for (k = 0; k < 3; k++)
            e[k] = s[0][k] - p[k];
        f = dot3(e, e);
    }
    *u = uu;
    *w = ww;
    return sqrt(f);
}

static void refined_eval_cb(const void *ctx, fsp_real u, fsp_real w, int second, fsp_real out[6][3])
{
    refined_eval((const refined *)ctx, u, w, second, out);
}

/* The closest point by damped Newton from (*u, *w); see fsp_fit_project. */
static fsp_real project(const refined *sf, const fsp_real p[3], fsp_real *u, fsp_real *w)
{
    return fspi_closest_newton(refined_eval_cb, sf, p, FSP_MASK_UMAX, FSP_MASK_WMAX, u, w);
}

/* ---- correction: projection on the knot cells' polynomials ---- */

/* The surface x y z on knot cell (su, sw) as Σ c[k][i][j] x^i y^j, x = u - su, y = w - sw:
 * patch[((su * SPANS_W + sw) * 3 + k) * K * K + i * K + j]. */
static void build_patches(fsp_real *patch, const fsp_real *cp, const span_poly *poly)
{
    int su, sw, a, b, i, j, k;
    for (su = 0; su < SPANS_U; su++)
        for (sw = 0; sw < SPANS_W; sw++) {
            fsp_real t[K][K][3]; /* [a][j][k] = Σ_b w-poly[b][j] P[su + a][sw + b][k] */
            fsp_real *out = patch + (size_t)(su * SPANS_W + sw) * 3 * K * K;
            memset(t, 0, sizeof t);
            for (a = 0; a < K; a++)
                for (b = 0; b < K; b++) {
                    const fsp_real *pt = cp + ((size_t)(su + a) * NW + (size_t)(sw + b)) * DIM;
                    for (j = 0; j < K; j++)
                        for (k = 0; k < 3; k++)
                            t[a][j][k] += poly->w[sw][b][j] * pt[k];
                }
            for (k = 0; k < 3; k++)
                for (i = 0; i < K; i++)
                    for (j = 0; j < K; j++) {
                        fsp_real v = 0;
                        for (a = 0; a < K; a++)
                            v += poly->u[su][a][i] * t[a][j][k];
                        out[(k * K + i) * K + j] = v;
                    }
        }
}

/* The point and its u and w partials from the patches. */
static void patch_eval(const fsp_real *patch, fsp_real u, fsp_real w, fsp_real s[3][3], int deriv)
{
    int su = u > 0 ? (int)u : 0, sw = w > 0 ? (int)w : 0, k, i;
    fsp_real x, y;
    const fsp_real *c;
    if (su > SPANS_U - 1)
        su = SPANS_U - 1;
    if (sw > SPANS_W - 1)
        sw = SPANS_W - 1;
    x = u - (fsp_real)su;
    y = w - (fsp_real)sw;
    c = patch + (size_t)(su * SPANS_W + sw) * 3 * K * K;
    for (k = 0; k < 3; k++, c += K * K) {
        fsp_real q[K], dq[K];
        for (i = 0; i < K; i++) {
            const fsp_real *ci = c + i * K;
            q[i] = ((ci[3] * y + ci[2]) * y + ci[1]) * y + ci[0];
            if (deriv)
                dq[i] = (3 * ci[3] * y + 2 * ci[2]) * y + ci[1];
        }
        s[0][k] = ((q[3] * x + q[2]) * x + q[1]) * x + q[0];
        if (deriv) {
            s[1][k] = (3 * q[3] * x + 2 * q[2]) * x + q[1];
            s[2][k] = ((dq[3] * x + dq[2]) * x + dq[1]) * x + dq[0];
        }
    }
}

/* A correction round's projection: Gauss–Newton from (*u, *w), a step kept only when it
 * does not raise the distance (else halved, at most twice), at most FSP_FIT_PROJECT_STEPS
 * steps, stopping once a step moves (u, w) by less than 1e-7 (the rounds continue from
 * there). The next fit moves the
 * surface anyway, so the foot points need not be exact; the error figures use project(). */
static fsp_real project_fast(const fsp_real *patch, const fsp_real p[3], fsp_real *u, fsp_real *w)
{
    fsp_real uu = clampr(*u, 0, FSP_MASK_UMAX), ww = clampr(*w, 0, FSP_MASK_WMAX);
    fsp_real s[3][3], e[3], f, f0;
    int it, k;
    patch_eval(patch, uu, ww, s, 1);
    for (k = 0; k < 3; k++)
        e[k] = s[0][k] - p[k];
    f0 = f = dot3(e, e);
    for (it = 0; it < FSP_FIT_PROJECT_STEPS; it++) {
        fsp_real a = dot3(s[1], s[1]), b = dot3(s[1], s[2]), c = dot3(s[2], s[2]);
        fsp_real gu = dot3(s[1], e), gw = dot3(s[2], e), det = a * c - b * b, du, dw, step = 1;
        fsp_real nu = uu, nw = ww;
        int tries, ok = 0;
        if (!(det > 1e-14 * (a * c + 1e-300)))
            break;
        du = -(c * gu - b * gw) / det;
        dw = -(a * gw - b * gu) / det;
        for (tries = 0; tries < 3 && !ok; tries++, step *= 0.5) {
            fsp_real ns[3][3], nf;
            nu = clampr(uu + step * du, 0, FSP_MASK_UMAX);
            nw = clampr(ww + step * dw, 0, FSP_MASK_WMAX);
            patch_eval(patch, nu, nw, ns, 0);
            nf = (ns[0][0] - p[0]) * (ns[0][0] - p[0]) + (ns[0][1] - p[1]) * (ns[0][1] - p[1]) +
                 (ns[0][2] - p[2]) * (ns[0][2] - p[2]);
            if (nf <= f) {
                f = nf;
                ok = 1;
            }
        }
        if (!ok)
            break;
        if (fabs(nu - uu) + fabs(nw - ww) < 1e-7 || it + 1 == FSP_FIT_PROJECT_STEPS) {
            uu = nu;
            ww = nw;
            break;
        }
        uu = nu;
        ww = nw;
        patch_eval(patch, uu, ww, s, 1);
        for (k = 0; k < 3; k++)
            e[k] = s[0][k] - p[k];
    }
    *u = uu;
    *w = ww;
    return f0;
}

/* Pinned parameters near a feature's Greville values are held by correction. */
static int held(const fsp_real uw[2], fsp_real radius)
{
    return (fabs(uw[0] - 4) <= radius || fabs(uw[0] - 7) <= radius) &&
           (fabs(uw[1] - 5) <= radius || fabs(uw[1] - 8) <= radius);
}

/* One projection pass of correction over the samples of every `step`-th row and column
 * that are valid and not held, onto the surface whose patches wk->patch holds: each moves
 * FSP_FIT_CORRECT_RELAX times the step to its projection. With `mv` (the coarse stage)
 * each also adds `beta` times its previous move mv[i] (not read when beta is 0) and mv[i]
 * becomes this pass's move. Returns the sum of the squared distances at the parameters
 * the pass started from (the fit's error there). */
static fsp_real project_pass(const work *wk, const fsp_scan *scan, const fsp_params *params,
                             fsp_real hold, int step, fsp_real (*mv)[2], fsp_real beta)
{
    fsp_real sse = 0;
    int g, h;
    for (g = 0; g < scan->rows; g += step)
        for (h = 0; h < scan->cols; h += step) {
            int i = g * scan->cols + h;
            fsp_real u0 = wk->uw[i][0], w0 = wk->uw[i][1], du, dw;
            if (!scan->valid[i] || (hold >= 0 && held(params->uw[i], hold)))
                continue;
            sse += project_fast(wk->patch, scan->xyz[i], &wk->uw[i][0], &wk->uw[i][1]);
            du = FSP_FIT_CORRECT_RELAX * (wk->uw[i][0] - u0);
            dw = FSP_FIT_CORRECT_RELAX * (wk->uw[i][1] - w0);
            if (mv && beta > 0) {
                du += beta * mv[i][0];
                dw += beta * mv[i][1];
            }
            wk->uw[i][0] = clampr(u0 + du, 0, FSP_MASK_UMAX);
            wk->uw[i][1] = clampr(w0 + dw, 0, FSP_MASK_WMAX);
            if (mv) {
                mv[i][0] = wk->uw[i][0] - u0;
                mv[i][1] = wk->uw[i][1] - w0;
            }
        }
    return sse;
}

/* The coarse grid's step for an R x C grid: every step-th row and column leaves about
 * FSP_FIT_COARSE_SAMPLES along the shorter side; 1 (the stage on every sample) below
 * twice that. */
static int coarse_step(int rows, int cols)
{
    int shorter = rows < cols ? rows : cols;
    return shorter < 2 * FSP_FIT_COARSE_SAMPLES ? 1 : shorter / FSP_FIT_COARSE_SAMPLES;
}

/* The coarse stage of the first correction round (fit.h): rounds of projection (with
 * momentum after the first) and refit on the samples of every step-th row and column,
 * starting from the surface `cp`, until
 * a round lowers their error by less than FSP_FIT_COARSE_GAIN (at most
 * FSP_FIT_COARSE_ROUNDS); then every other corrected sample moves by the bilinear blend
 * of the moves of the valid coarse samples around it. Returns the rounds done; on a
 * failed coarse solve the parameters are put back and it returns 0. */
static int coarse_stage(const work *wk, const fsp_scan *scan, const fsp_params *params,
                        const fsp_real *cp, const span_poly *poly, const float *weights,
                        smoothing sm, fsp_real tol, fsp_real hold, int step)
{
    solve_info info;
    fsp_real ccp[NCP * DIM], prev = -1;
    int round, points, g, h, rows = scan->rows, cols = scan->cols;
    memcpy(ccp, cp, sizeof ccp);
    for (round = 0; round < FSP_FIT_COARSE_ROUNDS; round++) {
        fsp_real sse;
        build_patches(wk->patch, ccp, poly);
        sse = project_pass(wk, scan, params, hold, step, wk->mv, round == 0 ? 0 : FSP_FIT_COARSE_MOMENTUM);
        if (prev >= 0 && !(sse < (1 - FSP_FIT_COARSE_GAIN) * prev))
            break;
        prev = sse;
        if (fit_general(ccp, scan, wk, weights, sm, tol, step, &points, &info, NULL) != FSP_OK) {
            memcpy(wk->uw, params->uw, sizeof(fsp_real[2]) * (size_t)rows * (size_t)cols);
            return 0;
        }
    }
    for (g = 0; g < rows; g++)
        for (h = 0; h < cols; h++) {
            int i = g * cols + h, g0 = g / step * step, h0 = h / step * step, a, b;
            fsp_real fr, fc, sum = 0, du = 0, dw = 0;
            if ((g % step == 0 && h % step == 0) || !scan->valid[i] ||
                (hold >= 0 && held(params->uw[i], hold)))
                continue;
            if (g0 + step > rows - 1)
                g0 = (rows - 1 - step) / step * step;
            if (h0 + step > cols - 1)
                h0 = (cols - 1 - step) / step * step;
            fr = clampr((fsp_real)(g - g0) / (fsp_real)step, 0, 1);
            fc = clampr((fsp_real)(h - h0) / (fsp_real)step, 0, 1);
            for (a = 0; a < 2; a++)
                for (b = 0; b < 2; b++) {
                    int j = (g0 + a * step) * cols + h0 + b * step;
                    fsp_real wt = (a ? fr : 1 - fr) * (b ? fc : 1 - fc);
                    if (!scan->valid[j] || !(wt > 0))
                        continue;
                    du += wt * (wk->uw[j][0] - params->uw[j][0]);
                    dw += wt * (wk->uw[j][1] - params->uw[j][1]);
                    sum += wt;
                }
            if (sum > 0) {
                wk->uw[i][0] = clampr(params->uw[i][0] + du / sum, 0, FSP_MASK_UMAX);
                wk->uw[i][1] = clampr(params->uw[i][1] + dw / sum, 0, FSP_MASK_WMAX);
            }
        }
    return round;
}

fsp_real fsp_fit_project_world(const fsp_mask *mask, const fsp_real *world, const fsp_real p[3],
                               fsp_real *u, fsp_real *w)
{
    refined sf;
    refined_init(&sf, mask, world);
    return project(&sf, p, u, w);
}

fsp_real fsp_fit_project(const fsp_mask *mask, const fsp_real p[3], fsp_real *u, fsp_real *w)
{
    return fsp_fit_project_world(mask, NULL, p, u, w);
}

/* Errors of `mask` (its overlays too) at parameters uw (one pair per sample). */
static void errors_at(fsp_fit_errors *er, const fsp_mask *mask, const fsp_scan *scan,
                      const fsp_real (*uw)[2], const float *weights)
{
    refined sf;
    fsp_real world[3 * FSP_REFINE_MAX_CPS];
    int i, n = scan->rows * scan->cols, used = 0;
    fsp_real sum = 0, sumc = 0, mx = 0, mxc = 0;
    if (mask->noverlays > 0)
        fsp_refine_resolve(mask, world);
    refined_init(&sf, mask, world);
    for (i = 0; i < n; i++) {
        fsp_real pt[6][3], e[3], d, dc, u = uw[i][0], w = uw[i][1];
        if (!scan->valid[i] || (weights && !(weights[i] > 0.0f)))
            continue;
        refined_eval(&sf, u, w, 0, pt);
        e[0] = pt[0][0] - scan->xyz[i][0];
        e[1] = pt[0][1] - scan->xyz[i][1];
        e[2] = pt[0][2] - scan->xyz[i][2];
        d = sqrt(dot3(e, e));
        dc = project(&sf, scan->xyz[i], &u, &w);
        if (dc > d)
            dc = d;
        sum += d * d;
        sumc += dc * dc;
        if (d > mx)
            mx = d;
        if (dc > mxc)
            mxc = dc;
        used++;
    }
    er->rms = used ? sqrt(sum / used) : 0;
    er->max = mx;
    er->rms_closest = used ? sqrt(sumc / used) : 0;
    er->max_closest = mxc;
}

void fsp_fit_errors_compute(fsp_fit_errors *errors, const fsp_mask *mask, const fsp_scan *scan,
                            const fsp_params *params, int skip_closest)
{
    fsp_fit_errors e;
    errors_at(&e, mask, scan, (const fsp_real(*)[2])params->uw, NULL);
    if (skip_closest) {
        e.rms_closest = 0;
        e.max_closest = 0;
    }
    *errors = e;
}

/* ---- the fit ---- */

/* The auto rule's refusals (fit.h). */
static fsp_result refuse_points(fsp_diag *diag, int valid)
{
    return fspi_diag_fail(diag, FSP_E_TOO_FEW_POINTS, 0, "points",
                          "%d valid samples cannot decide the %d control points", valid, NCP);
}

static fsp_result refuse_undetermined(fsp_diag *diag, const solve_info *info)
{
    return fspi_diag_index(diag, info->first,
                           fspi_diag_fail(diag, FSP_E_TOO_FEW_POINTS, 0, "cp",
                                          "%d of the %d control points (%.0f %%) are not decided by the "
                                          "data, the first (%d, %d); the smoothness term alone would shape "
                                          "them (at most %d are left to it)",
                                          info->undetermined, NCP, 100.0 * info->undetermined / NCP,
                                          info->first / NW, info->first % NW,
                                          FSP_FIT_AUTO_MAX_UNDETERMINED));
}

fsp_result fsp_fit_grid(fsp_mask *mask, const fsp_scan *scan, const fsp_params *params,
                        const fsp_fit_desc *desc, void *work_bytes, size_t work_size,
                        fsp_fit_report *report, fsp_diag *diag)
{
    fsp_fit_desc d;
    fsp_fit_report rep;
    fsp_mask m;
    work wk;
    span_poly poly;
    fsp_real cp[NCP * DIM], hold;
    smoothing sm;
    solve_info info;
    int i, n, round, step, complete = 1, points = 0, valid = 0;
    fsp_result r;
    assert(mask && scan && params && work_bytes);
    memset(&d, 0, sizeof d);
    if (desc)
        d = *desc;
    memset(&rep, 0, sizeof rep);
    if (((uintptr_t)work_bytes & 7u) != 0 || work_size < fsp_fit_workspace_size(scan))
        return fspi_diag_fail(diag, FSP_E_BUFFER, 0, "work",
                             "the workspace needs %zu bytes, 8-byte aligned",
                             fsp_fit_workspace_size(scan));
    if (params->rows != scan->rows || params->cols != scan->cols || scan->rows < 2 || scan->cols < 2)
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "params",
                             "parameters for %d x %d do not fit the %d x %d grid", params->rows,
                             params->cols, scan->rows, scan->cols);
    if (d.corrections < 0 || d.corrections > FSP_FIT_MAX_CORRECTIONS)
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "corrections",
                             "%d correction rounds: allowed 0..%d", d.corrections,
                             FSP_FIT_MAX_CORRECTIONS);
    if (!(d.floor_coverage <= 1))
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "floor_coverage",
                              "floor_coverage is %g: allowed up to 1", d.floor_coverage);
    if (!(d.smooth <= 1e6) || !(d.hold_radius <= 20))
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, !(d.smooth <= 1e6) ? "smooth" : "hold_radius",
                             "%s is %g: allowed up to %g", !(d.smooth <= 1e6) ? "smooth" : "hold_radius",
                             !(d.smooth <= 1e6) ? d.smooth : d.hold_radius, !(d.smooth <= 1e6) ? 1e6 : 20.0);
    sm.mode = d.smooth == 0 ? SMOOTH_AUTO : d.smooth < 0 ? SMOOTH_NONE : SMOOTH_FIXED;
    sm.lambda = d.smooth > 0 ? d.smooth : FSP_FIT_SMOOTH_DEFAULT;
    sm.floor_cov = d.floor_coverage < 0 ? 0 : d.floor_coverage == 0 ? FSP_FIT_FLOOR_COVERAGE : d.floor_coverage;
    hold = (params->kind != FSP_PARAM_PINNED && params->kind != FSP_PARAM_REGISTERED) || d.hold_radius < 0 ? -1
           : d.hold_radius == 0                                  ? FSP_FIT_HOLD_DEFAULT
                                                                 : d.hold_radius;
    layout(&wk, work_bytes, scan->rows, scan->cols);
    n = scan->rows * scan->cols;
    for (i = 0; i < n; i++) {
        if (!scan->valid[i])
            complete = 0;
        if (d.weights && !(d.weights[i] >= 0.0f && isfinite(d.weights[i])))
            return fspi_diag_index(diag, i,
                                   fspi_diag_fail(diag, FSP_E_RANGE, 0, "weight",
                                                  "weight of sample %d (row %d, col %d) is %g; weights must be finite and >= 0",
                                                  i, i / scan->cols, i % scan->cols, (double)d.weights[i]));
        if (!isfinite(params->uw[i][0]) || !isfinite(params->uw[i][1]))
            return fspi_diag_index(diag, i,
                                   fspi_diag_fail(diag, FSP_E_NOT_FINITE, 0, "params",
                                                  "the parameter of sample %d is not finite", i));
        wk.uw[i][0] = params->uw[i][0];
        wk.uw[i][1] = params->uw[i][1];
        if (scan->valid[i] && (!d.weights || d.weights[i] > 0.0f))
            valid++;
    }
    if (sm.mode == SMOOTH_AUTO && valid < NCP)
        return refuse_points(diag, valid);
    {
        int separable_ok = params->separable && complete && !d.weights;
        if (d.path == FSP_FIT_SEPARABLE && !separable_ok)
            return fspi_diag_fail(diag, FSP_E_UNSUPPORTED, 0, "path",
                                 "the separable path needs a complete grid, separable parameters and no weights");
        rep.path = d.path == FSP_FIT_GENERAL || !separable_ok ? FSP_FIT_GENERAL : FSP_FIT_SEPARABLE;
    }
    if (rep.path == FSP_FIT_SEPARABLE)
        r = fit_separable(cp, scan, params, &wk, sm, d.rel_tol, &points, &info, diag);
    else
        r = fit_general(cp, scan, &wk, d.weights, sm, d.rel_tol, 1, &points, &info, diag);
    if (r != FSP_OK)
        return r;
    rep.auto_refuses = valid < NCP || info.undetermined > FSP_FIT_AUTO_MAX_UNDETERMINED;
    if (sm.mode == SMOOTH_AUTO && rep.auto_refuses)
        return refuse_undetermined(diag, &info);

    m = *mask;
    memcpy(&m.cp[0][0][0], cp, sizeof cp);
    if (!d.skip_errors)
        errors_at(&rep.round[0], &m, scan, (const fsp_real(*)[2])wk.uw, d.weights);
    if (d.round_fn)
        d.round_fn(d.round_user, 0, &m, (const fsp_real(*)[2])wk.uw);
    poly_init(&poly);
    step = coarse_step(scan->rows, scan->cols);
    for (round = 1; round <= d.corrections; round++) {
        /* The first round's projection is the coarse stage unless it is turned off. */
        if (round > 1 || d.coarse < 0 ||
            (rep.coarse_rounds = coarse_stage(&wk, scan, params, &m.cp[0][0][0], &poly, d.weights,
                                              sm, d.rel_tol, hold, step)) == 0) {
            build_patches(wk.patch, &m.cp[0][0][0], &poly);
            project_pass(&wk, scan, params, hold, 1, NULL, 0);
        }
        r = fit_general(cp, scan, &wk, d.weights, sm, d.rel_tol, 1, &points, &info, diag);
        if (r != FSP_OK)
            return r;
        memcpy(&m.cp[0][0][0], cp, sizeof cp);
        if (!d.skip_errors)
            errors_at(&rep.round[round], &m, scan, (const fsp_real(*)[2])wk.uw, d.weights);
        if (d.round_fn)
            d.round_fn(d.round_user, round, &m, (const fsp_real(*)[2])wk.uw);
    }
    rep.corrections = d.corrections;
    rep.points = points;
    rep.smooth = info.lambda;
    rep.undetermined = info.undetermined;
    rep.min_pivot = info.min_pivot;
    rep.floored = info.floored;
    rep.min_coverage = info.min_coverage;
    rep.errors = rep.round[d.corrections];
    if (d.uw_out)
        memcpy(d.uw_out, wk.uw, sizeof(fsp_real[2]) * (size_t)n);
    *mask = m;
    if (report)
        *report = rep;
    return FSP_OK;
}
