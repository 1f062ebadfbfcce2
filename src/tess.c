/* src/tess.c — tessellation of the mask (see include/facespline/tess.h): the per-frame
 * separable tessellator with its plan, and the point-by-point reference.
 *
 * The separable one computes the basis functions of the nu + nw parameter values once
 * (the plan), then per frame contracts the control net along u for each grid row and
 * along w for each vertex of the row: 4 terms per value instead of 16, and no knot
 * search. */
#include <assert.h>
#include <math.h>
#include <string.h>

#include "facespline/tess.h"

#define K FSP_MASK_ORDER

static int grid_ok(int nu, int nw)
{
    return nu >= 2 && nu <= FSP_TESS_MAX && nw >= 2 && nw <= FSP_TESS_MAX;
}

static int side_u(int nu)
{
    return nu ? nu : FSP_TESS_DEFAULT_NU;
}

static int side_w(int nw)
{
    return nw ? nw : FSP_TESS_DEFAULT_NW;
}

static fsp_real param_u(int i, int nu)
{
    return FSP_MASK_UMAX * (fsp_real)i / (fsp_real)(nu - 1);
}

static fsp_real param_w(int j, int nw)
{
    return FSP_MASK_WMAX * (fsp_real)j / (fsp_real)(nw - 1);
}

/* The normal where dS/du x dS/dw vanishes (a collapsed boundary row or column): the
 * normal a step inside the domain, else (0, 0, 1). The one place this rule lives. */
static void collapsed_normal(const fsp_surface *s, fsp_real u, fsp_real w, fsp_real n[3])
{
    fsp_real ui = u < 5 ? u + 1e-4 : u - 1e-4, wi = w < 6.5 ? w + 1e-4 : w - 1e-4;
    if (!fsp_surface_normal(s, ui, wi, n)) {
        n[0] = n[1] = 0;
        n[2] = 1;
    }
}

int fsp_tess_vertex_count(int nu, int nw)
{
    return side_u(nu) * side_w(nw);
}

int fsp_tess_index_count(int nu, int nw)
{
    return 6 * (side_u(nu) - 1) * (side_w(nw) - 1);
}

/* (a, b, c) and (b, d, c) of cell (i, j): counter-clockwise seen from the front, where w
 * runs to the right and u downwards. */
static void cell_triangles(uint32_t *idx, int i, int j, int nw)
{
    uint32_t a = (uint32_t)(i * nw + j), b = a + (uint32_t)nw, c = a + 1, d = b + 1;
    idx[0] = a;
    idx[1] = b;
    idx[2] = c;
    idx[3] = b;
    idx[4] = d;
    idx[5] = c;
}

int fsp_mask_tessellate(const fsp_mask *mask, const fsp_tess *tess)
{
    fsp_surface s;
    int nu = side_u(tess->nu), nw = side_w(tess->nw), i, j, tris = 0;
    assert(mask && tess && tess->positions && tess->indices);
    if (!grid_ok(nu, nw))
        return -1;
    fsp_mask_surface(mask, &s);
    for (i = 0; i < nu; i++) {
        fsp_real u = param_u(i, nu);
        for (j = 0; j < nw; j++) {
            fsp_real w = param_w(j, nw);
            fsp_real p[FSP_MASK_DIM], du[FSP_MASK_DIM], dw[FSP_MASK_DIM];
            size_t v = (size_t)i * (size_t)nw + (size_t)j;
            fsp_surface_eval(&s, u, w, p, du, dw);
            tess->positions[3 * v + 0] = (float)p[0];
            tess->positions[3 * v + 1] = (float)p[1];
            tess->positions[3 * v + 2] = (float)p[2];
            if (tess->normals) {
                fsp_real n[3];
                if (!fsp_surface_normal(&s, u, w, n))
                    collapsed_normal(&s, u, w, n);
                tess->normals[3 * v + 0] = (float)n[0];
                tess->normals[3 * v + 1] = (float)n[1];
                tess->normals[3 * v + 2] = (float)n[2];
            }
            if (tess->texcoords) {
                tess->texcoords[2 * v + 0] = (float)p[3];
                tess->texcoords[2 * v + 1] = (float)p[4];
            }
            if (tess->params) {
                tess->params[2 * v + 0] = (float)u;
                tess->params[2 * v + 1] = (float)w;
            }
        }
    }
    for (i = 0; i + 1 < nu; i++)
        for (j = 0; j + 1 < nw; j++) {
            if (tess->skip_trimmed) {
                fsp_real uc = FSP_MASK_UMAX * ((fsp_real)i + 0.5) / (fsp_real)(nu - 1);
                fsp_real wc = FSP_MASK_WMAX * ((fsp_real)j + 0.5) / (fsp_real)(nw - 1);
                if (fsp_mask_trim_at(mask, uc, wc) >= 0)
                    continue;
            }
            cell_triangles(tess->indices + 3 * tris, i, j, nw);
            tris += 2;
        }
    return tris;
}

int fsp_tess_indices(uint32_t *indices, int nu, int nw)
{
    int i, j, tris = 0;
    nu = side_u(nu);
    nw = side_w(nw);
    if (!grid_ok(nu, nw))
        return -1;
    for (i = 0; i + 1 < nu; i++)
        for (j = 0; j + 1 < nw; j++) {
            cell_triangles(indices + 3 * tris, i, j, nw);
            tris += 2;
        }
    return tris;
}

/* ---- the plan ---- */

/* Per parameter value: the K basis values, then their K derivatives. */
typedef struct tess_basis {
    fsp_real b[2 * K];
} tess_basis;

/* The plan is this header, then nu + nw tess_basis, then nu + nw first control-point
 * indices (span - K + 1). Offsets, not pointers, so it may be copied. */
struct fsp_tess_plan {
    int nu, nw;
};

static size_t plan_bytes(int nu, int nw)
{
    size_t head = (sizeof(fsp_tess_plan) + sizeof(fsp_real) - 1) / sizeof(fsp_real) *
                  sizeof(fsp_real);
    return head + (size_t)(nu + nw) * (sizeof(tess_basis) + sizeof(int));
}

static const tess_basis *plan_basis(const fsp_tess_plan *p)
{
    return (const tess_basis *)(const void *)((const char *)p + plan_bytes(0, 0));
}

static const int *plan_first(const fsp_tess_plan *p)
{
    return (const int *)(const void *)(plan_basis(p) + p->nu + p->nw);
}

size_t fsp_tess_plan_size(int nu, int nw)
{
    nu = side_u(nu);
    nw = side_w(nw);
    return grid_ok(nu, nw) ? plan_bytes(nu, nw) : 0;
}

fsp_result fsp_tess_plan_init(fsp_tess_plan **plan, int nu, int nw, void *mem, size_t size)
{
    fsp_tess_plan *p = mem;
    tess_basis *basis;
    int *first, i;
    const fsp_real *ku = fsp_mask_knots_u(), *kw = fsp_mask_knots_w();
    assert(plan);
    nu = side_u(nu);
    nw = side_w(nw);
    if (!grid_ok(nu, nw))
        return FSP_E_RANGE;
    if (!mem || size < plan_bytes(nu, nw) || ((uintptr_t)mem & 7u) != 0)
        return FSP_E_BUFFER;
    p->nu = nu;
    p->nw = nw;
    basis = (tess_basis *)(void *)((char *)p + plan_bytes(0, 0));
    first = (int *)(void *)(basis + nu + nw);
    for (i = 0; i < nu + nw; i++) {
        int along_u = i < nu;
        const fsp_real *kn = along_u ? ku : kw;
        int n = along_u ? FSP_MASK_ROWS : FSP_MASK_COLS;
        fsp_real t = along_u ? param_u(i, nu) : param_w(i - nu, nw);
        int span = fsp_bspline_span(kn, n, K, t);
        fsp_bspline_basis(kn, K, span, t, 1, basis[i].b);
        first[i] = span - K + 1;
    }
    *plan = p;
    return FSP_OK;
}

void fsp_tess_plan_grid(const fsp_tess_plan *plan, int *nu, int *nw)
{
    *nu = plan->nu;
    *nw = plan->nw;
}

/* ---- the per-frame tessellator ---- */

/* What one grid row holds per control column: x y z s t along the row, then the three
 * u-derivatives of x y z. */
#define ROW_VALUES 8

fsp_result fsp_tess_run(const fsp_tess_plan *plan, const fsp_mask *mask,
                        const fsp_tess_buffers *out)
{
    const tess_basis *bu, *bw;
    const int *ru, *cw;
    int i, j, c, k, d, r, nu, nw;
    fsp_surface s;
    assert(plan && mask && out);
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++)
            for (d = 0; d < FSP_MASK_DIM; d++)
                if (!isfinite(mask->cp[r][c][d]))
                    return FSP_E_NOT_FINITE;
    nu = plan->nu;
    nw = plan->nw;
    bu = plan_basis(plan);
    bw = bu + nu;
    ru = plan_first(plan);
    cw = ru + nu;
    fsp_mask_surface(mask, &s);
    for (i = 0; i < nu; i++) {
        /* Contract along u: row[c] = S(u_i, column c) and dS/du there. */
        fsp_real row[FSP_MASK_COLS][ROW_VALUES];
        const fsp_real *b = bu[i].b;
        const fsp_real(*cp)[FSP_MASK_COLS][FSP_MASK_DIM] = mask->cp + ru[i];
        fsp_real u = param_u(i, nu);
        for (c = 0; c < FSP_MASK_COLS; c++) {
            for (d = 0; d < FSP_MASK_DIM; d++)
                row[c][d] = b[0] * cp[0][c][d] + b[1] * cp[1][c][d] + b[2] * cp[2][c][d] +
                            b[3] * cp[3][c][d];
            for (d = 0; d < 3; d++)
                row[c][FSP_MASK_DIM + d] = b[K + 0] * cp[0][c][d] + b[K + 1] * cp[1][c][d] +
                                           b[K + 2] * cp[2][c][d] + b[K + 3] * cp[3][c][d];
        }
        for (j = 0; j < nw; j++) {
            /* Contract along w: a[0..4] the point, a[5..7] dS/du; pw dS/dw. */
            const fsp_real *e = bw[j].b;
            fsp_real(*q)[ROW_VALUES] = row + cw[j];
            fsp_real a[ROW_VALUES], pw[3], n[3], len2;
            size_t v = (size_t)i * (size_t)nw + (size_t)j;
            for (d = 0; d < ROW_VALUES; d++) {
                fsp_real acc = 0;
                for (k = 0; k < K; k++)
                    acc += e[k] * q[k][d];
                a[d] = acc;
            }
            for (d = 0; d < 3; d++) {
                fsp_real acc = 0;
                for (k = 0; k < K; k++)
                    acc += e[K + k] * q[k][d];
                pw[d] = acc;
            }
            n[0] = a[6] * pw[2] - a[7] * pw[1];
            n[1] = a[7] * pw[0] - a[5] * pw[2];
            n[2] = a[5] * pw[1] - a[6] * pw[0];
            len2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
            if (len2 > 0) {
                fsp_real inv = 1 / sqrt(len2);
                n[0] *= inv;
                n[1] *= inv;
                n[2] *= inv;
            } else {
                collapsed_normal(&s, u, param_w(j, nw), n);
            }
            if (out->vertices) {
                float *o = out->vertices + (size_t)FSP_TESS_VERTEX_FLOATS * v;
                o[0] = (float)a[0];
                o[1] = (float)a[1];
                o[2] = (float)a[2];
                o[3] = (float)n[0];
                o[4] = (float)n[1];
                o[5] = (float)n[2];
                o[6] = (float)a[3];
                o[7] = (float)a[4];
            }
            if (out->positions)
                for (d = 0; d < 3; d++)
                    out->positions[3 * v + (size_t)d] = (float)a[d];
            if (out->normals)
                for (d = 0; d < 3; d++)
                    out->normals[3 * v + (size_t)d] = (float)n[d];
            if (out->texcoords) {
                out->texcoords[2 * v] = (float)a[3];
                out->texcoords[2 * v + 1] = (float)a[4];
            }
            if (out->params) {
                out->params[2 * v] = (float)u;
                out->params[2 * v + 1] = (float)param_w(j, nw);
            }
        }
    }
    return FSP_OK;
}
