/* src/register.c — registered parameters: pinned (u, w) corrected by registering the head's
 * surface features to a template's on the (u, w) lattice (include/facespline/register.h). */
#include <assert.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "facespline/register.h"
#include "facespline/solve.h"
#include "text_int.h"

#define NU FSP_TEMPLATE_NU
#define NW FSP_TEMPLATE_NW
#define NN (NU * NW)
#define STEP FSP_TEMPLATE_STEP
#define NF 4                                        /* the most features a node carries */
#define SPANS_U_MAX 10
#define SPANS_W_MAX 13
#define NC_MAX ((SPANS_U_MAX + 3) * (SPANS_W_MAX + 3))
#define NX_MAX (2 * NC_MAX)                         /* unknowns: du's and dw's coefficients */
#define DEFAULT_SPANS_U 10
#define DEFAULT_SPANS_W 13
#define DEFAULT_SMOOTH 3e-4
#define DEFAULT_MAX_SHIFT 1.0
#define DEFAULT_ITERATIONS 6
#define DEFAULT_HOLD 0.5
/* Penalty weights (against a data term that is a mean over the lattice's nodes) that hold
 * the field at 0 at the four points and on the domain's edges; what remains at the points
 * is removed exactly afterwards. */
#define PIN_WEIGHT 10.0
#define EDGE_WEIGHT 1.0
/* A ridge on the coefficients, relative to the smoothness weight: coefficients that no
 * node sees (outside the domain's corners) stay defined. */
#define RIDGE 1e-3
/* The normals' detail: each scale's normals minus their blur by DETAIL_WIDE lattice steps
 * (2 knot spans), so that a head's overall slant (a flatter face, a sloping forehead) does
 * not drag the match; positions are matched as they are. */
#define DETAIL_WIDE 10.0
/* The blur scales, in lattice steps, coarse to fine. */
static const fsp_real blur_sigma[] = { 4.0, 2.0, 1.0 };
#define NSCALES ((int)(sizeof blur_sigma / sizeof blur_sigma[0]))
/* Cost of a node whose template point falls off the template's skin (per feature). */
#define OFF_COST 0.25

/* The workspace, carved from the caller's bytes. */
typedef struct reg_work {
    fsp_template *head;      /* the head's features under its pinned parameters */
    fsp_real *wsum;          /* NN: splatting weights */
    fsp_real *hf, *tf;       /* NN * NF: blurred head and template features */
    fsp_real *hv, *tv;       /* NN: 1 where the blurred feature is defined */
    fsp_real *tg;            /* NN * NF * 2: the template features' u and w derivatives */
    fsp_real *tmp;           /* NN * (NF + 1): the blur's intermediate */
    fsp_real *a, *b, *c, *c_try; /* NX_MAX^2, NX_MAX, NX_MAX, NX_MAX */
    fsp_real (*d)[2];        /* rows * cols: the field at each sample */
    void *pmem;              /* fsp_params_bytes(rows, cols): the pinned parameters */
    size_t pmem_size;
} reg_work;

static size_t reals_needed(void)
{
    return (size_t)NN * (1 + 2 * NF + 2 + 2 * NF + NF + 1) + (size_t)NX_MAX * NX_MAX + 3 * (size_t)NX_MAX;
}

size_t fsp_register_workspace_size(int rows, int cols)
{
    size_t pb = fsp_params_bytes(rows, cols);
    if (pb == 0)
        return 0;
    return sizeof(fsp_template) + sizeof(fsp_real) * (reals_needed() + 2 * (size_t)rows * (size_t)cols) + pb +
           64;
}

static int carve(reg_work *w, void *work, size_t size, int rows, int cols)
{
    unsigned char *m = work;
    fsp_real *r;
    size_t need = fsp_register_workspace_size(rows, cols);
    if (!work || need == 0 || size < need || (uintptr_t)m % 8 != 0)
        return 0;
    w->head = (fsp_template *)(void *)m;
    m += (sizeof(fsp_template) + 7) / 8 * 8;
    r = (fsp_real *)(void *)m;
    w->wsum = r, r += NN;
    w->hf = r, r += NN * NF;
    w->tf = r, r += NN * NF;
    w->hv = r, r += NN;
    w->tv = r, r += NN;
    w->tg = r, r += NN * NF * 2;
    w->tmp = r, r += NN * (NF + 1);
    w->a = r, r += NX_MAX * NX_MAX;
    w->b = r, r += NX_MAX;
    w->c = r, r += NX_MAX;
    w->c_try = r, r += NX_MAX;
    w->d = (fsp_real(*)[2])(void *)r, r += 2 * (size_t)rows * (size_t)cols;
    w->pmem = r;
    w->pmem_size = fsp_params_bytes(rows, cols);
    return 1;
}

/* The template lattice's cell of (fu, fw), in lattice steps within [0, NU - 1] x [0, NW - 1]:
 * its nodes (i, j), (i, j + 1), (i + 1, j), (i + 1, j + 1) as indices i NW + j, and their
 * bilinear weights. */
static void lattice_cell(fsp_real fu, fsp_real fw, int n[4], fsp_real wt[4])
{
    int i = (int)fu, j = (int)fw;
    fsp_real a, b;
    i = i > NU - 2 ? NU - 2 : i;
    j = j > NW - 2 ? NW - 2 : j;
    a = fu - i;
    b = fw - j;
    n[0] = i * NW + j, n[1] = n[0] + 1, n[2] = n[0] + NW, n[3] = n[2] + 1;
    wt[0] = (1 - a) * (1 - b), wt[1] = (1 - a) * b, wt[2] = a * (1 - b), wt[3] = a * b;
}

static fsp_real dot3(const fsp_real a[3], const fsp_real b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* The difference of the grid along one direction at sample (g, h): central where both
 * neighbours are valid, one-sided where one is; 0 when neither. */
static int grid_diff(const fsp_scan *s, int g, int h, int dg, int dh, fsp_real out[3])
{
    int k, i0 = g * s->cols + h, ia = -1, ib = -1;
    if (g + dg < s->rows && h + dh < s->cols && s->valid[(g + dg) * s->cols + h + dh])
        ia = (g + dg) * s->cols + h + dh;
    if (g - dg >= 0 && h - dh >= 0 && s->valid[(g - dg) * s->cols + h - dh])
        ib = (g - dg) * s->cols + h - dh;
    if (ia < 0 && ib < 0)
        return 0;
    if (ia < 0)
        ia = i0;
    if (ib < 0)
        ib = i0;
    for (k = 0; k < 3; k++)
        out[k] = s->xyz[ia][k] - s->xyz[ib][k];
    return 1;
}

/* How far (in samples) the frame looks for skin round a point that lies in a hole (an eye
 * opening modelled as a hole): the nearest valid sample stands in for it. */
#define NEAR_SEARCH 12

static int nearest_valid(const fsp_scan *s, fsp_real row, fsp_real col, fsp_real p[3])
{
    int g0 = (int)floor(row + 0.5), h0 = (int)floor(col + 0.5), g, h, best = -1;
    fsp_real bd = 0;
    for (g = g0 - NEAR_SEARCH; g <= g0 + NEAR_SEARCH; g++)
        for (h = h0 - NEAR_SEARCH; h <= h0 + NEAR_SEARCH; h++) {
            fsp_real d;
            if (g < 0 || h < 0 || g >= s->rows || h >= s->cols || !s->valid[g * s->cols + h])
                continue;
            d = (g - row) * (g - row) + (h - col) * (h - col);
            if (best < 0 || d < bd)
                best = g * s->cols + h, bd = d;
        }
    if (best < 0)
        return 0;
    memcpy(p, s->xyz[best], sizeof(fsp_real[3]));
    return 1;
}

/* A grid is upright, y up (the head frame; facespline-formats(5)). */
static const fsp_real grid_up[3] = { 0, 1, 0 };

/* The features of scan under params into t (w->wsum as scratch); see fsp_template_from_scan. */
static fsp_result make_features(fsp_template *t, fsp_real *wsum, const fsp_scan *scan, const fsp_params *params,
                                const fsp_landmarks *lm, fsp_diag *diag)
{
    fsp_real p[FSP_FEATURE_COUNT][3];
    fsp_frame fr;
    fsp_result r;
    int f, g, h, i, j, k, nvalid = 0;
    if (params->rows != scan->rows || params->cols != scan->cols)
        return FSP_E_RANGE;
    r = fsp_landmarks_check(lm, scan->rows, scan->cols, diag);
    if (r != FSP_OK)
        return r;
    for (f = 0; f < FSP_FEATURE_COUNT; f++)
        if (!fsp_scan_point(scan, lm->row[f], lm->col[f], p[f]) && !nearest_valid(scan, lm->row[f], lm->col[f], p[f]))
            return fspi_diag_fail(diag, FSP_E_LANDMARKS, 0, fsp_feature_name((fsp_feature)f),
                                  "no valid sample within %d samples of the point", NEAR_SEARCH);
    /* the posing paths' face frame (fsp_facs_frame): y is the grid's up made orthogonal to the
     * eye line, which does not pitch with the face's profile as the eye-to-mouth line does */
    if (fsp_frame_from_points_up(&fr, (const fsp_real(*)[3])p, grid_up) != FSP_OK)
        return fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "frame", "the four points span no face frame");
    memset(t, 0, sizeof *t);
    for (k = 0; k < NN; k++)
        wsum[k] = 0;
    for (g = 0; g < scan->rows; g++)
        for (h = 0; h < scan->cols; h++) {
            int s = g * scan->cols + h;
            fsp_real dr[3], dc[3], n[3], q[3], loc[3], nl[3], len, fu, fw;
            if (!scan->valid[s] || !grid_diff(scan, g, h, 1, 0, dr) || !grid_diff(scan, g, h, 0, 1, dc))
                continue;
            /* rows run down the face and columns to the subject's left: dr x dc points out */
            n[0] = dr[1] * dc[2] - dr[2] * dc[1];
            n[1] = dr[2] * dc[0] - dr[0] * dc[2];
            n[2] = dr[0] * dc[1] - dr[1] * dc[0];
            len = sqrt(dot3(n, n));
            if (!(len > 0) || !isfinite(len))
                continue;
            for (k = 0; k < 3; k++)
                q[k] = scan->xyz[s][k] - fr.origin[k];
            loc[0] = dot3(q, fr.x) / fr.unit;
            loc[1] = dot3(q, fr.y) / fr.unit;
            loc[2] = dot3(q, fr.z) / fr.unit;
            nl[0] = dot3(n, fr.x) / len;
            nl[1] = dot3(n, fr.y) / len;
            nl[2] = dot3(n, fr.z) / len;
            fu = params->uw[s][0] / STEP;
            fw = params->uw[s][1] / STEP;
            if (!(fu >= 0 && fu <= NU - 1 && fw >= 0 && fw <= NW - 1))
                continue;
            {
                fsp_real wt[4];
                int cell[4], q4;
                lattice_cell(fu, fw, cell, wt);
                for (q4 = 0; q4 < 4; q4++) {
                    int ni = cell[q4] / NW, nj = cell[q4] % NW;
                    wsum[cell[q4]] += wt[q4];
                    for (k = 0; k < 3; k++) {
                        t->pos[ni][nj][k] += wt[q4] * loc[k];
                        t->nrm[ni][nj][k] += wt[q4] * nl[k];
                    }
                }
            }
        }
    for (i = 0; i < NU; i++)
        for (j = 0; j < NW; j++) {
            fsp_real ws = wsum[i * NW + j], len;
            if (!(ws > 1e-3)) {
                memset(t->pos[i][j], 0, sizeof t->pos[i][j]);
                memset(t->nrm[i][j], 0, sizeof t->nrm[i][j]);
                continue;
            }
            len = sqrt(dot3(t->nrm[i][j], t->nrm[i][j]));
            if (!(len > 0)) {
                memset(t->pos[i][j], 0, sizeof t->pos[i][j]);
                continue;
            }
            for (k = 0; k < 3; k++) {
                t->pos[i][j][k] /= ws;
                t->nrm[i][j][k] /= len;
            }
            t->valid[i][j] = 1;
            nvalid++;
        }
    if (nvalid < NN / 4)
        return fspi_diag_fail(diag, FSP_E_TOO_FEW_POINTS, 0, "lattice",
                              "fewer than a quarter of the lattice's nodes have samples");
    return FSP_OK;
}

fsp_result fsp_template_from_scan(fsp_template *tpl, const fsp_scan *scan, const fsp_params *params,
                                  const fsp_landmarks *lm, void *work, size_t work_size, fsp_diag *diag)
{
    reg_work w;
    fsp_result r;
    assert(tpl && scan && params && lm);
    if (!carve(&w, work, work_size, scan->rows, scan->cols))
        return FSP_E_BUFFER;
    r = make_features(w.head, w.wsum, scan, params, lm, diag);
    if (r != FSP_OK)
        return r;
    memcpy(tpl, w.head, sizeof *tpl);
    return FSP_OK;
}

fsp_result fsp_template_check(const fsp_template *t, fsp_diag *diag)
{
    int i, j, k, n = 0;
    assert(t);
    for (i = 0; i < NU; i++)
        for (j = 0; j < NW; j++) {
            fsp_real len;
            if (!t->valid[i][j])
                continue;
            for (k = 0; k < 3; k++)
                if (!isfinite(t->pos[i][j][k]) || !isfinite(t->nrm[i][j][k]))
                    return fspi_diag_index(diag, i * NW + j,
                                           fspi_diag_fail(diag, FSP_E_NOT_FINITE, 0, "node", "a value is not finite"));
            len = sqrt(dot3(t->nrm[i][j], t->nrm[i][j]));
            if (!(fabs(len - 1) <= 1e-3))
                return fspi_diag_index(diag, i * NW + j,
                                       fspi_diag_fail(diag, FSP_E_RANGE, 0, "node", "a normal is not of unit length"));
            n++;
        }
    if (n < NN / 4)
        return fspi_diag_fail(diag, FSP_E_TOO_FEW_POINTS, 0, "lattice", "fewer than a quarter of the nodes are valid");
    return FSP_OK;
}

/* The features registration matches, of node (i, j) of t, into f[NF]; their number. */
static int node_features(const fsp_template *t, int i, int j, fsp_register_data data, fsp_real f[NF])
{
    switch (data) {
    case FSP_REGISTER_POSITIONS:
        f[0] = t->pos[i][j][0], f[1] = t->pos[i][j][1];
        return 2;
    case FSP_REGISTER_BOTH:
        f[0] = t->nrm[i][j][0], f[1] = t->nrm[i][j][1];
        f[2] = t->pos[i][j][0], f[3] = t->pos[i][j][1];
        return 4;
    case FSP_REGISTER_NORMALS:
    default:
        f[0] = t->nrm[i][j][0], f[1] = t->nrm[i][j][1];
        return 2;
    }
}

/* One direction of a normalised Gaussian blur: in[node * nf + k] weighted by v -> out. */
static void blur_pass(fsp_real *out, const fsp_real *in, int nf, fsp_real sigma, int along_u)
{
    int i, j, k, t, rad = (int)ceil(3 * sigma);
    fsp_real kern[64];
    if (rad > 63)
        rad = 63;
    for (t = 0; t <= rad; t++)
        kern[t] = exp(-0.5 * t * t / (sigma * sigma));
    for (i = 0; i < NU; i++)
        for (j = 0; j < NW; j++) {
            fsp_real acc[NF + 1] = { 0, 0, 0, 0, 0 };
            for (t = -rad; t <= rad; t++) {
                int ii = along_u ? i + t : i, jj = along_u ? j : j + t;
                const fsp_real *src;
                fsp_real kw = kern[t < 0 ? -t : t];
                if (ii < 0 || ii >= NU || jj < 0 || jj >= NW)
                    continue;
                src = in + (ii * NW + jj) * (nf + 1);
                for (k = 0; k <= nf; k++)
                    acc[k] += kw * src[k];
            }
            for (k = 0; k <= nf; k++)
                out[(i * NW + j) * (nf + 1) + k] = acc[k];
        }
}

/* The features of t blurred by sigma lattice steps into f (NN * NF) and v (1 where at least
 * half the blur's weight falls on valid nodes), with tmp as scratch. */
static void blurred_features(fsp_real *f, fsp_real *v, const fsp_template *t, fsp_register_data data, int nf,
                             fsp_real sigma, fsp_real *tmp, fsp_real *tmp2)
{
    int i, j, k, rad = (int)ceil(3 * sigma), q;
    fsp_real total = 0;
    for (i = 0; i < NU; i++)
        for (j = 0; j < NW; j++) {
            fsp_real *o = tmp + (i * NW + j) * (nf + 1), ft[NF];
            if (t->valid[i][j]) {
                node_features(t, i, j, data, ft);
                for (k = 0; k < nf; k++)
                    o[k] = ft[k];
                o[nf] = 1;
            } else {
                for (k = 0; k <= nf; k++)
                    o[k] = 0;
            }
        }
    blur_pass(tmp2, tmp, nf, sigma, 0);
    blur_pass(tmp, tmp2, nf, sigma, 1);
    if (rad > 63)
        rad = 63;
    for (q = -rad; q <= rad; q++)
        total += exp(-0.5 * q * q / (sigma * sigma));
    total *= total;
    for (i = 0; i < NN; i++) {
        const fsp_real *s = tmp + i * (nf + 1);
        v[i] = s[nf] >= 0.5 * total ? 1 : 0;
        for (k = 0; k < nf; k++)
            f[i * NF + k] = v[i] > 0 ? s[k] / s[nf] : 0;
    }
}

/* The same minus a blur by `wide` steps: the features' local detail, without the head's
 * overall slant. */
static void detail_features(fsp_real *f, fsp_real *v, const fsp_template *t, fsp_register_data data, int nf,
                            fsp_real sigma, fsp_real wide, fsp_real *tmp, fsp_real *tmp2, fsp_real *g)
{
    int i, k;
    blurred_features(f, v, t, data, nf, sigma, tmp, tmp2);
    if (!(wide > 0))
        return;
    blurred_features(g, g + NN * NF, t, data, nf, wide, tmp, tmp2);
    for (i = 0; i < NN; i++)
        for (k = 0; k < nf; k++)
            if (data != FSP_REGISTER_POSITIONS && k < 2)
                f[i * NF + k] -= g[i * NF + k];
}

/* Derivatives of the blurred template features along u and w (per knot span). */
static void feature_gradients(fsp_real *g, const fsp_real *f, const fsp_real *v, int nf)
{
    int i, j, k;
    for (i = 0; i < NU; i++)
        for (j = 0; j < NW; j++) {
            int n = i * NW + j, dir;
            for (dir = 0; dir < 2; dir++) {
                int nm, np;
                fsp_real span;
                if (dir == 0) {
                    nm = i > 0 && v[n - NW] > 0 ? n - NW : n;
                    np = i < NU - 1 && v[n + NW] > 0 ? n + NW : n;
                } else {
                    nm = j > 0 && v[n - 1] > 0 ? n - 1 : n;
                    np = j < NW - 1 && v[n + 1] > 0 ? n + 1 : n;
                }
                span = (nm != n) + (np != n);
                for (k = 0; k < nf; k++)
                    g[(n * NF + k) * 2 + dir] = span > 0 ? (f[np * NF + k] - f[nm * NF + k]) / (span * STEP) : 0;
            }
        }
}

/* The blurred template at (u, w): features and their derivatives; 0 off its skin. */
static int template_at(fsp_real f[NF], fsp_real gr[NF][2], const fsp_real *tf, const fsp_real *tv,
                       const fsp_real *tg, int nf, fsp_real u, fsp_real w)
{
    fsp_real fu = u / STEP, fw = w / STEP, wt[4];
    int k, n[4], q;
    /* a point pushed past the domain's edge takes the edge's value: no jump in the cost */
    if (!isfinite(fu) || !isfinite(fw))
        return 0;
    fu = fu < 0 ? 0 : fu > NU - 1 ? NU - 1 : fu;
    fw = fw < 0 ? 0 : fw > NW - 1 ? NW - 1 : fw;
    lattice_cell(fu, fw, n, wt);
    for (q = 0; q < 4; q++)
        if (!(tv[n[q]] > 0))
            return 0;
    for (k = 0; k < nf; k++) {
        f[k] = gr[k][0] = gr[k][1] = 0;
        for (q = 0; q < 4; q++) {
            f[k] += wt[q] * tf[n[q] * NF + k];
            gr[k][0] += wt[q] * tg[(n[q] * NF + k) * 2];
            gr[k][1] += wt[q] * tg[(n[q] * NF + k) * 2 + 1];
        }
    }
    return 1;
}

/* The uniform cubic B-spline basis on [0, top] with `spans` spans: the first function's
 * index and the four values at x. */
static int basis(fsp_real out[4], fsp_real x, fsp_real top, int spans)
{
    fsp_real t = x / (top / spans), s;
    int k = (int)floor(t);
    k = k < 0 ? 0 : k > spans - 1 ? spans - 1 : k;
    s = t - k;
    out[0] = (1 - s) * (1 - s) * (1 - s) / 6;
    out[1] = (3 * s * s * s - 6 * s * s + 4) / 6;
    out[2] = (-3 * s * s * s + 3 * s * s + 3 * s + 1) / 6;
    out[3] = s * s * s / 6;
    return k;
}

typedef struct field {
    int su, sw, nc;          /* spans, coefficients per component */
} field;

/* The field's 16 coefficient indices (of one component) and weights at (u, w). */
static void field_support(const field *fd, fsp_real u, fsp_real w, int idx[16], fsp_real wt[16])
{
    fsp_real bu[4], bw[4];
    int ku = basis(bu, u, FSP_MASK_UMAX, fd->su), kw = basis(bw, w, FSP_MASK_WMAX, fd->sw), a, b;
    for (a = 0; a < 4; a++)
        for (b = 0; b < 4; b++) {
            idx[a * 4 + b] = (ku + a) * (fd->sw + 3) + kw + b;
            wt[a * 4 + b] = bu[a] * bw[b];
        }
}

static void field_eval(const field *fd, const fsp_real *c, fsp_real u, fsp_real w, fsp_real out[2])
{
    int idx[16], q;
    fsp_real wt[16];
    field_support(fd, u, w, idx, wt);
    out[0] = out[1] = 0;
    for (q = 0; q < 16; q++) {
        out[0] += wt[q] * c[idx[q]];
        out[1] += wt[q] * c[fd->nc + idx[q]];
    }
}

/* What a registration's cost needs: the workspace, the field's shape, the number of
 * features and the smoothness weight. */
typedef struct reg_ctx {
    const reg_work *w;
    field fd;
    int nf;
    fsp_real smooth;
} reg_ctx;

/* Adds weight * d d^T to a and weight * d (target - d.c) to b, for a sparse d. */
static void add_row(fsp_real *a, fsp_real *b, int n, const int *idx, const fsp_real *val, int m, fsp_real weight,
                    fsp_real resid)
{
    int p, q;
    for (p = 0; p < m; p++) {
        b[idx[p]] += weight * val[p] * resid;
        for (q = 0; q < m; q++)
            a[idx[p] * n + idx[q]] += weight * val[p] * val[q];
    }
}

/* The regularisation and penalty rows, one at a time: calls emit for each with its sparse
 * entries; used both for the cost and for the normal equations. */
typedef void (*row_fn)(void *user, const int *idx, const fsp_real *val, int m, fsp_real weight);

static void reg_rows(const reg_ctx *x, row_fn emit, void *user)
{
    const field *fd = &x->fd;
    int comp, a, b, f, q;
    int nb = fd->sw + 3, na = fd->su + 3;
    /* thin-plate second differences of each component's coefficients */
    for (comp = 0; comp < 2; comp++) {
        int base = comp * fd->nc;
        for (a = 0; a < na; a++)
            for (b = 0; b < nb; b++) {
                int idx[4];
                fsp_real val[4];
                if (a > 0 && a < na - 1) {
                    idx[0] = base + (a - 1) * nb + b, idx[1] = base + a * nb + b, idx[2] = base + (a + 1) * nb + b;
                    val[0] = 1, val[1] = -2, val[2] = 1;
                    emit(user, idx, val, 3, x->smooth);
                }
                if (b > 0 && b < nb - 1) {
                    idx[0] = base + a * nb + b - 1, idx[1] = base + a * nb + b, idx[2] = base + a * nb + b + 1;
                    val[0] = 1, val[1] = -2, val[2] = 1;
                    emit(user, idx, val, 3, x->smooth);
                }
                if (a < na - 1 && b < nb - 1) {
                    idx[0] = base + a * nb + b, idx[1] = base + a * nb + b + 1;
                    idx[2] = base + (a + 1) * nb + b, idx[3] = base + (a + 1) * nb + b + 1;
                    val[0] = 1, val[1] = -1, val[2] = -1, val[3] = 1;
                    emit(user, idx, val, 4, 2 * x->smooth);
                }
                idx[0] = base + a * nb + b;
                val[0] = 1;
                emit(user, idx, val, 1, RIDGE * x->smooth);
            }
    }
    /* 0 at the four points */
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        int r, c, idx[16];
        fsp_real wt[16];
        fsp_feature_cp((fsp_feature)f, &r, &c);
        field_support(fd, (fsp_real)(r - 1), (fsp_real)(c - 1), idx, wt);
        emit(user, idx, wt, 16, PIN_WEIGHT);
        for (q = 0; q < 16; q++)
            idx[q] += fd->nc;
        emit(user, idx, wt, 16, PIN_WEIGHT);
    }
    /* du = 0 on u = 0 and u = 10, dw = 0 on w = 0 and w = 13 */
    for (b = 0; b < NW; b++)
        for (a = 0; a < 2; a++) {
            int idx[16];
            fsp_real wt[16];
            field_support(fd, a ? FSP_MASK_UMAX : 0, b * STEP, idx, wt);
            emit(user, idx, wt, 16, EDGE_WEIGHT / NW);
        }
    for (a = 0; a < NU; a++)
        for (b = 0; b < 2; b++) {
            int idx[16];
            fsp_real wt[16];
            field_support(fd, a * STEP, b ? FSP_MASK_WMAX : 0, idx, wt);
            for (q = 0; q < 16; q++)
                idx[q] += fd->nc;
            emit(user, idx, wt, 16, EDGE_WEIGHT / NU);
        }
}

/* A row's value at the coefficients c: sum of val[p] c[idx[p]]. */
static fsp_real row_dot(const int *idx, const fsp_real *val, int m, const fsp_real *c)
{
    fsp_real s = 0;
    int p;
    for (p = 0; p < m; p++)
        s += val[p] * c[idx[p]];
    return s;
}

typedef struct cost_acc {
    const fsp_real *c;
    fsp_real sum;
} cost_acc;

static void cost_row(void *user, const int *idx, const fsp_real *val, int m, fsp_real weight)
{
    cost_acc *ca = user;
    fsp_real s = row_dot(idx, val, m, ca->c);
    ca->sum += weight * s * s;
}

typedef struct normal_acc {
    fsp_real *a, *b;
    const fsp_real *c;
    int n;
} normal_acc;

static void normal_row(void *user, const int *idx, const fsp_real *val, int m, fsp_real weight)
{
    normal_acc *na = user;
    add_row(na->a, na->b, na->n, idx, val, m, weight, -row_dot(idx, val, m, na->c));
}

/* The data cost (mean over the head's nodes) of c, and with a, b non-NULL the data part of
 * the Gauss–Newton normal equations for a step from c. */
static fsp_real data_term(const reg_ctx *x, const fsp_real *c, fsp_real *a, fsp_real *b, int *used)
{
    const reg_work *w = x->w;
    int i, j, k, q, n = 2 * x->fd.nc, nodes = 0, m = 0;
    fsp_real sum = 0;
    for (i = 0; i < NU; i++)
        for (j = 0; j < NW; j++)
            nodes += w->hv[i * NW + j] > 0;
    if (nodes == 0)
        return 0;
    for (i = 0; i < NU; i++)
        for (j = 0; j < NW; j++) {
            int node = i * NW + j, idx[32];
            fsp_real u = i * STEP, ww = j * STEP, d[2], f[NF], gr[NF][2], wt[16], val[32];
            if (!(w->hv[node] > 0))
                continue;
            field_eval(&x->fd, c, u, ww, d);
            if (!template_at(f, gr, w->tf, w->tv, w->tg, x->nf, u + d[0], ww + d[1])) {
                sum += OFF_COST * x->nf;
                continue;
            }
            m++;
            if (a)
                field_support(&x->fd, u, ww, idx, wt);
            for (k = 0; k < x->nf; k++) {
                fsp_real r = w->hf[node * NF + k] - f[k];
                sum += r * r;
                if (!a)
                    continue;
                for (q = 0; q < 16; q++) {
                    idx[16 + q] = idx[q] + x->fd.nc;
                    val[q] = gr[k][0] * wt[q];
                    val[16 + q] = gr[k][1] * wt[q];
                }
                add_row(a, b, n, idx, val, 32, 1.0 / nodes, r);
            }
        }
    if (used)
        *used = m;
    return sum / nodes;
}

static fsp_real total_cost(const reg_ctx *x, const fsp_real *c, int *used)
{
    cost_acc ca;
    ca.c = c;
    ca.sum = 0;
    reg_rows(x, cost_row, &ca);
    return data_term(x, c, NULL, NULL, used) + ca.sum;
}

/* Gauss–Newton at one blur scale from x->w->c; returns FSP_OK or FSP_E_SINGULAR. */
static fsp_result solve_scale(const reg_ctx *x, int iterations, fsp_diag *diag)
{
    const reg_work *w = x->w;
    int n = 2 * x->fd.nc, it, k, half;
    fsp_real cost = total_cost(x, w->c, NULL);
    for (it = 0; it < iterations; it++) {
        normal_acc na;
        fsp_result r;
        memset(w->a, 0, sizeof(fsp_real) * (size_t)n * (size_t)n);
        memset(w->b, 0, sizeof(fsp_real) * (size_t)n);
        data_term(x, w->c, w->a, w->b, NULL);
        na.a = w->a, na.b = w->b, na.c = w->c, na.n = n;
        reg_rows(x, normal_row, &na);
        r = fsp_solve_cholesky(w->a, n, w->b, 1, 0, NULL, diag);
        if (r != FSP_OK)
            return r;
        /* a step that raises the cost is halved, up to four times, then the scale ends */
        for (half = 0; half < 5; half++) {
            fsp_real t = ldexp(1.0, -half), c2;
            for (k = 0; k < n; k++)
                w->c_try[k] = w->c[k] + t * w->b[k];
            c2 = total_cost(x, w->c_try, NULL);
            if (c2 < cost) {
                memcpy(w->c, w->c_try, sizeof(fsp_real) * (size_t)n);
                cost = c2;
                break;
            }
        }
        if (half == 5)
            break;
    }
    return FSP_OK;
}

/* 1 when every grid row's w and every column's u rises strictly under pinned + s * d. */
static int monotone(const fsp_params *p, const fsp_real (*d)[2], fsp_real s)
{
    int g, h;
    for (g = 0; g < p->rows; g++)
        for (h = 0; h < p->cols; h++) {
            int i = g * p->cols + h;
            if (h + 1 < p->cols && !(p->uw[i + 1][1] + s * d[i + 1][1] > p->uw[i][1] + s * d[i][1]))
                return 0;
            if (g + 1 < p->rows &&
                !(p->uw[i + p->cols][0] + s * d[i + p->cols][0] > p->uw[i][0] + s * d[i][0]))
                return 0;
        }
    return 1;
}

fsp_result fsp_param_register(fsp_params *params, const fsp_scan *scan, const fsp_landmarks *lm,
                              const fsp_template *tpl, const fsp_register_desc *desc, void *work,
                              size_t work_size, fsp_register_report *report, fsp_diag *diag)
{
    static const fsp_register_desc zero_desc;
    reg_work w;
    reg_ctx x;
    fsp_params pin;
    fsp_result r;
    fsp_real max_shift, eps[FSP_FEATURE_COUNT][2], mx = 0, s, ss = 0, taper;
    int iterations, sc, i, f, g, h, nvalid = 0, used = 0;
    fsp_register_report rep;
    assert(params && scan && lm);
    if (!desc)
        desc = &zero_desc;
    if (!tpl)
        return fspi_diag_fail(diag, FSP_E_MISSING, 0, "template", "no template to register to");
    if ((int)desc->data < 0 || (int)desc->data > FSP_REGISTER_BOTH)
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "data", "not a registration data term");
    if (desc->spans_u < 0 || desc->spans_u > SPANS_U_MAX || desc->spans_w < 0 || desc->spans_w > SPANS_W_MAX ||
        (desc->spans_u == 0) != (desc->spans_w == 0))
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "spans", "the field's spans are 1..10 x 1..13, or both 0");
    if (!(desc->smooth >= 0) || !isfinite(desc->smooth))
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "smooth", "the smoothness weight is not a number >= 0");
    if (!(desc->max_shift >= 0) || !isfinite(desc->max_shift))
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "max_shift", "the largest shift is not a number >= 0");
    if (!isfinite(desc->hold) || desc->hold > 3)
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "hold", "the hold radius is a number <= 3 knot spans");
    if (desc->iterations < 0 || desc->iterations > 100)
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "iterations", "iterations are 0..100");
    if (scan->rows < 2 || scan->cols < 2)
        return FSP_E_RANGE;
    if (scan->rows > params->max_rows || scan->cols > params->max_cols)
        return FSP_E_BUFFER;
    if (!carve(&w, work, work_size, scan->rows, scan->cols))
        return FSP_E_BUFFER;
    if ((r = fsp_template_check(tpl, diag)) != FSP_OK)
        return r;
    if ((r = fsp_params_init(&pin, scan->rows, scan->cols, w.pmem, w.pmem_size)) != FSP_OK)
        return r;
    if ((r = fsp_param_pinned(&pin, scan, lm, diag)) != FSP_OK)
        return r;
    if ((r = make_features(w.head, w.wsum, scan, &pin, lm, diag)) != FSP_OK)
        return r;
    x.w = &w;
    x.fd.su = desc->spans_u ? desc->spans_u : DEFAULT_SPANS_U;
    x.fd.sw = desc->spans_w ? desc->spans_w : DEFAULT_SPANS_W;
    x.fd.nc = (x.fd.su + 3) * (x.fd.sw + 3);
    x.nf = desc->data == FSP_REGISTER_BOTH ? 4 : 2;
    x.smooth = desc->smooth > 0 ? desc->smooth : DEFAULT_SMOOTH;
    max_shift = desc->max_shift > 0 ? desc->max_shift : DEFAULT_MAX_SHIFT;
    iterations = desc->iterations > 0 ? desc->iterations : DEFAULT_ITERATIONS;
    taper = desc->hold < 0 ? 0 : desc->hold > 0 ? desc->hold : DEFAULT_HOLD;
    memset(w.c, 0, sizeof(fsp_real) * (size_t)(2 * x.fd.nc));
    for (sc = 0; sc < NSCALES; sc++) {
        detail_features(w.hf, w.hv, w.head, desc->data, x.nf, blur_sigma[sc], DETAIL_WIDE, w.tmp, w.a, w.tg);
        detail_features(w.tf, w.tv, tpl, desc->data, x.nf, blur_sigma[sc], DETAIL_WIDE, w.tmp, w.a, w.tg);
        feature_gradients(w.tg, w.tf, w.tv, x.nf);
        if ((r = solve_scale(&x, iterations, diag)) != FSP_OK)
            return r;
    }
    memset(&rep, 0, sizeof rep);
    memset(w.c_try, 0, sizeof(fsp_real) * (size_t)(2 * x.fd.nc));
    rep.cost_before = data_term(&x, w.c_try, NULL, NULL, NULL);
    rep.cost_after = data_term(&x, w.c, NULL, NULL, &used);
    rep.nodes = used;
    /* what the penalty left at the four points, removed by their bilinear interpolant */
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        int rr, cc;
        fsp_feature_cp((fsp_feature)f, &rr, &cc);
        field_eval(&x.fd, w.c, (fsp_real)(rr - 1), (fsp_real)(cc - 1), eps[f]);
    }
    for (g = 0; g < scan->rows; g++)
        for (h = 0; h < scan->cols; h++) {
            int k = g * scan->cols + h;
            fsp_real u = pin.uw[k][0], ww = pin.uw[k][1], lu[2], lw[2], len;
            field_eval(&x.fd, w.c, u, ww, w.d[k]);
            lu[0] = (7 - u) / 3, lu[1] = (u - 4) / 3;     /* eyes at u = 4, mouth at u = 7 */
            lw[0] = (8 - ww) / 3, lw[1] = (ww - 5) / 3;   /* right side w = 5, left w = 8 */
            for (i = 0; i < 2; i++)
                w.d[k][i] -= eps[FSP_RIGHT_EYE][i] * lu[0] * lw[0] + eps[FSP_LEFT_EYE][i] * lu[0] * lw[1] +
                             eps[FSP_RIGHT_MOUTH][i] * lu[1] * lw[0] + eps[FSP_LEFT_MOUTH][i] * lu[1] * lw[1];
            if (taper > 0) {
                /* the field fades out towards the points: the features and the AU regions
                 * round them keep their pinned parameters, as the fit's hold does */
                fsp_real near = 1e30, t;
                for (f = 0; f < FSP_FEATURE_COUNT; f++) {
                    int rr, cc;
                    fsp_real du, dw;
                    fsp_feature_cp((fsp_feature)f, &rr, &cc);
                    du = fabs(u - (rr - 1));
                    dw = fabs(ww - (cc - 1));
                    near = fmin(near, fmax(du, dw));
                }
                t = (near - taper) / taper;
                t = t < 0 ? 0 : t > 1 ? 1 : t;
                t = t * t * (3 - 2 * t);
                w.d[k][0] *= t;
                w.d[k][1] *= t;
            }
            if (g == 0 || g == scan->rows - 1)
                w.d[k][0] = 0;
            if (h == 0 || h == scan->cols - 1)
                w.d[k][1] = 0;
            len = sqrt(w.d[k][0] * w.d[k][0] + w.d[k][1] * w.d[k][1]);
            mx = len > mx ? len : mx;
        }
    s = mx > max_shift ? max_shift / mx : 1;
    for (i = 0; i < 12 && !monotone(&pin, (const fsp_real(*)[2])w.d, s); i++)
        s *= 0.5;
    if (i == 12)
        s = 0;
    rep.scale = s;
    rep.max_shift = s * mx;
    for (i = 0; i < scan->rows * scan->cols; i++)
        if (scan->valid[i]) {
            ss += s * s * (w.d[i][0] * w.d[i][0] + w.d[i][1] * w.d[i][1]);
            nvalid++;
        }
    rep.rms_shift = nvalid ? sqrt(ss / nvalid) : 0;
    params->rows = scan->rows;
    params->cols = scan->cols;
    params->kind = FSP_PARAM_REGISTERED;
    params->separable = 0;
    for (i = 0; i < scan->rows * scan->cols; i++) {
        params->uw[i][0] = pin.uw[i][0] + s * w.d[i][0];
        params->uw[i][1] = pin.uw[i][1] + s * w.d[i][1];
    }
    if (report)
        *report = rep;
    return FSP_OK;
}

/* One pass over a `facespline-template 1` file: validates everything; with `out`, stores
 * the nodes too (the first pass has none, so a bad file leaves the output untouched). */
static fsp_result template_pass(fsp_template *out, const char *buf, size_t len, fsp_diag *diag)
{
    unsigned char seen[NN];
    fspi_text t;
    fsp_result r;
    int have_lattice = 0, nodes = 0, k;
    memset(seen, 0, sizeof seen);
    fspi_text_init(&t, buf, len);
    if ((r = fspi_text_header(&t, "facespline-template", 1, diag)) != FSP_OK)
        return r;
    while (fspi_text_next_line(&t)) {
        if (fspi_text_accept(&t, "lattice")) {
            int a, b;
            fsp_real s;
            if (have_lattice)
                return fspi_text_fail(&t, diag, FSP_E_DUPLICATE, "lattice", "a second lattice line");
            if ((r = fspi_text_int(&t, 1, 100000, &a, "lattice", diag)) != FSP_OK ||
                (r = fspi_text_int(&t, 1, 100000, &b, "lattice", diag)) != FSP_OK ||
                (r = fspi_text_real(&t, &s, "lattice", diag)) != FSP_OK ||
                (r = fspi_text_line_end(&t, "lattice", diag)) != FSP_OK)
                return r;
            if (a != NU || b != NW || !(fabs(s - STEP) <= 1e-9))
                return fspi_text_fail(&t, diag, FSP_E_RANGE, "lattice", "the lattice must be %d %d %g", NU, NW,
                                      STEP);
            have_lattice = 1;
        } else if (fspi_text_accept(&t, "node")) {
            int i, j;
            fsp_real v[6], len2;
            if (!have_lattice)
                return fspi_text_fail(&t, diag, FSP_E_MISSING, "lattice", "a node before the lattice line");
            if ((r = fspi_text_int(&t, 0, NU - 1, &i, "node", diag)) != FSP_OK ||
                (r = fspi_text_int(&t, 0, NW - 1, &j, "node", diag)) != FSP_OK)
                return r;
            for (k = 0; k < 6; k++)
                if ((r = fspi_text_real(&t, &v[k], k < 3 ? "position" : "normal", diag)) != FSP_OK)
                    return r;
            if ((r = fspi_text_line_end(&t, "node", diag)) != FSP_OK)
                return r;
            if (seen[i * NW + j])
                return fspi_diag_index(diag, i * NW + j,
                                       fspi_text_fail(&t, diag, FSP_E_DUPLICATE, "node", "node %d %d given twice", i, j));
            len2 = sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5]);
            if (!(fabs(len2 - 1) <= 1e-3))
                return fspi_diag_index(diag, i * NW + j,
                                       fspi_text_fail(&t, diag, FSP_E_RANGE, "normal", "the normal is not of unit length"));
            seen[i * NW + j] = 1;
            nodes++;
            if (out)
                for (k = 0; k < 3; k++) {
                    out->pos[i][j][k] = v[k];
                    out->nrm[i][j][k] = v[3 + k] / len2; /* unit length, so it writes back */
                }
        } else {
            return fspi_text_fail(&t, diag, FSP_E_SYNTAX, t.word, "unknown keyword '%s'", t.word);
        }
    }
    if (!have_lattice)
        return fspi_diag_fail(diag, FSP_E_MISSING, t.line, "lattice", "no lattice line");
    if (nodes < NN / 4)
        return fspi_diag_fail(diag, FSP_E_TOO_FEW_POINTS, t.line, "node",
                              "%d nodes: fewer than a quarter of the lattice's %d", nodes, NN);
    if (out)
        for (k = 0; k < NN; k++) {
            out->valid[k / NW][k % NW] = seen[k];
            if (!seen[k]) {
                memset(out->pos[k / NW][k % NW], 0, sizeof out->pos[0][0]);
                memset(out->nrm[k / NW][k % NW], 0, sizeof out->nrm[0][0]);
            }
        }
    return FSP_OK;
}

fsp_result fsp_template_read(fsp_template *tpl, const char *buf, size_t len, fsp_diag *diag)
{
    fsp_result r;
    assert(tpl && (buf || len == 0));
    if ((r = template_pass(NULL, buf, len, diag)) != FSP_OK)
        return r;
    return template_pass(tpl, buf, len, diag);
}

fsp_result fsp_template_write(const fsp_template *t, fsp_sink_fn sink, void *user)
{
    fspi_out o;
    int i, j, k;
    assert(t && sink);
    fspi_out_init(&o, sink, user);
    fspi_out_printf(&o, "facespline-template 1\nlattice %d %d %.1f\n", NU, NW, STEP);
    for (i = 0; i < NU; i++)
        for (j = 0; j < NW; j++) {
            if (!t->valid[i][j])
                continue;
            fspi_out_printf(&o, "node %d %d", i, j);
            for (k = 0; k < 3; k++)
                fspi_out_printf(&o, " %.9g", t->pos[i][j][k]);
            for (k = 0; k < 3; k++)
                fspi_out_printf(&o, " %.9g", t->nrm[i][j][k]);
            fspi_out_printf(&o, "\n");
        }
    return fspi_out_finish(&o);
}
