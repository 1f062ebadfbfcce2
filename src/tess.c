/* src/tess.c — tessellation of the mask (see include/facespline/tess.h): the per-frame
 * separable tessellator with its plan, and the point-by-point reference.
 *
 * The separable one computes the basis functions of the nu + nw parameter values once
 * (the plan), then per frame contracts the control net along u for each grid row and
 * along w for each vertex of the row: 4 terms per value instead of 16, and no knot
 * search. Its output is float, and so is its arithmetic: four vertices a step in GCC/Clang
 * vector extensions (SSE, NEON), plain C otherwise (and with -DFSP_NO_VECTOR_EXT). Where
 * SSE is there a few steps use its intrinsics; -DFSP_NO_SSE builds the extensions' generic
 * code instead, what aarch64 runs, so that x86 tests it too (make check-vecext). As in
 * fsp_mask_tessellate, a vertex's values depend on its 4 x 4 control points only, bit for
 * bit, so moving some control points leaves the rest of the surface exactly as it was.
 * Where dS/du and dS/dw are near parallel or near zero, float cannot give the normal's
 * direction, and that vertex's normal is computed in double as fsp_mask_tessellate does. */
#include <assert.h>
#include <math.h>
#include <string.h>

#if defined(__GNUC__) && !defined(FSP_NO_VECTOR_EXT) && defined(__SSE__) && !defined(FSP_NO_SSE)
#define TESS_SSE 1
#include <xmmintrin.h>
#else
#define TESS_SSE 0
#endif

#include "facespline/refine.h"
#include "facespline/tess.h"
#include "vec_int.h"

#define K FSP_MASK_ORDER
/* The per-frame tessellator writes out the four terms of the cubic basis. */
typedef char tess_order_is_4[K == 4 ? 1 : -1];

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

/* A partial derivative of the surface at most TESS_COLLAPSED times the largest
 * control point coordinate long (per parameter unit) is zero: a collapsed row or column.
 * Rounding alone leaves a collapsed row's dS/dw about 1e-16 of the coordinates long, and
 * away from the origin its cross product with dS/du would give a normal of noise. */
#define TESS_COLLAPSED 1e-12

/* The largest squared length of a control point's x y z. */
static fsp_real net_size2(const fsp_mask *mask)
{
    fsp_real size2 = 0;
    int r, c;
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++) {
            const fsp_real *q = mask->cp[r][c];
            fsp_real q2 = fspi_dot3(q, q);
            size2 = q2 > size2 ? q2 : size2;
        }
    return size2;
}

/* The unit normal du x dw of the surface from its partials; 0 where it vanishes or a
 * partial is collapsed (TESS_COLLAPSED; size2 from net_size2). */
static int partials_normal(const fsp_real *du, const fsp_real *dw, fsp_real size2, fsp_real n[3])
{
    const fsp_real tiny = TESS_COLLAPSED * TESS_COLLAPSED * size2;
    fsp_real len;
    fspi_cross3(n, du, dw);
    len = fspi_norm3(n);
    if (!(fspi_dot3(du, du) > tiny) || !(fspi_dot3(dw, dw) > tiny) || !(len > 0.0)) {
        n[0] = n[1] = n[2] = 0.0;
        return 0;
    }
    n[0] /= len;
    n[1] /= len;
    n[2] /= len;
    return 1;
}

/* The unit normal of the (refined) mask at (u, w), in double. Where it collapses (a
 * collapsed boundary row or column) the normal a step inside the domain, else (0, 0, 1).
 * The one place this rule lives. */
static void mask_normal(const fsp_mask *mask, fsp_real size2, fsp_real u, fsp_real w,
                        const fsp_real *du, const fsp_real *dw, fsp_real n[3])
{
    fsp_real p[FSP_MASK_DIM], di[FSP_MASK_DIM], wi[FSP_MASK_DIM];
    fsp_real ui = u < 5 ? u + 1e-4 : u - 1e-4, wn = w < 6.5 ? w + 1e-4 : w - 1e-4;
    if (!du || !dw) {
        fsp_mask_eval(mask, u, w, p, di, wi);
        du = di;
        dw = wi;
    }
    if (partials_normal(du, dw, size2, n))
        return;
    fsp_mask_eval(mask, ui, wn, p, di, wi);
    if (!partials_normal(di, wi, size2, n)) {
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
    fsp_real size2;
    int nu = side_u(tess->nu), nw = side_w(tess->nw), i, j, tris = 0;
    assert(mask && tess && tess->positions && tess->indices);
    if (!grid_ok(nu, nw))
        return -1;
    size2 = net_size2(mask);
    for (i = 0; i < nu; i++) {
        fsp_real u = param_u(i, nu);
        for (j = 0; j < nw; j++) {
            fsp_real w = param_w(j, nw);
            fsp_real p[FSP_MASK_DIM], du[FSP_MASK_DIM], dw[FSP_MASK_DIM];
            size_t v = (size_t)i * (size_t)nw + (size_t)j;
            fsp_mask_eval(mask, u, w, p, du, dw);
            tess->positions[3 * v + 0] = (float)p[0];
            tess->positions[3 * v + 1] = (float)p[1];
            tess->positions[3 * v + 2] = (float)p[2];
            if (tess->normals) {
                fsp_real n[3];
                mask_normal(mask, size2, u, w, du, dw, n);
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

/* ---- the overlays of a refined mask ---- */

/* The overlays of one level summed on the global uniform lattice of that level: function
 * m along u has support [m h, (m + 4) h], m = 0 .. 10 2^L - 4 (13 2^L - 4 along w). An
 * overlay's free control point (i, j) is lattice function (u0 2^L + i, w0 2^L + j), so
 * the overlays of a level add up to one spline there, evaluated separably as the base. */
#define LAT_U ((10 << FSP_REFINE_MAX_LEVEL) - 3)
#define LAT_W ((13 << FSP_REFINE_MAX_LEVEL) - 3)

/* The uniform cubic B-splines g - 3 .. g at t (span g of spacing 1 / inv_h, clamped to
 * the lattice's spans), values b and derivatives db; returns g. */
static int ov_basis(float t, float inv_h, int spans, float b[4], float db[4])
{
    const float sixth = 1.0f / 6.0f;
    float x = t * inv_h, f, gg;
    int g = (int)floorf(x);
    g = g < 0 ? 0 : g > spans - 1 ? spans - 1 : g;
    f = x - (float)g;
    gg = 1.0f - f;
    b[0] = gg * gg * gg * sixth;
    b[1] = (3.0f * f * f * f - 6.0f * f * f + 4.0f) * sixth;
    b[2] = (-3.0f * f * f * f + 3.0f * f * f + 3.0f * f + 1.0f) * sixth;
    b[3] = f * f * f * sixth;
    db[0] = -0.5f * gg * gg * inv_h;
    db[1] = 0.5f * (3.0f * f * f - 4.0f * f) * inv_h;
    db[2] = 0.5f * (-3.0f * f * f + 2.0f * f + 1.0f) * inv_h;
    db[3] = 0.5f * f * f * inv_h;
    return g;
}

/* ---- the plan ---- */

/* Along u, per grid row: the first control row of its span (span - K + 1), the K basis
 * values and their K derivatives. */
typedef struct tess_row {
    int first;
    float b[K], db[K];
} tess_row;

/* Along w, per block of LANES consecutive vertices of a row: the control columns first ..
 * first + width - 1 that any of them uses, and per column the basis value (c) and
 * derivative (dc) of each vertex, 0 where the column is outside its span; w of each. */
#define LANES 4
typedef struct tess_block {
    int first, width, lanes, pad;
    float w[LANES];
    float c[FSP_MASK_COLS][LANES], dc[FSP_MASK_COLS][LANES];
} tess_block;

/* For the overlays of a refined mask (see "the overlays" below), per level L: along u per
 * grid row the span g of the level's uniform lattice and the values and derivatives of
 * its functions g - 3 .. g; along w per block the window of lattice functions its lanes
 * use (width 0: wider than OV_WINDOW, evaluated lane by lane). */
#define OV_WINDOW 8
typedef struct ov_urow {
    int g;
    float b[4], db[4];
} ov_urow;
typedef struct ov_wblock {
    int first, width;
    float c[OV_WINDOW][LANES], dc[OV_WINDOW][LANES];
} ov_wblock;

/* The base's basis at the points of the finest overlay lattice, t = m 2^-FSP_REFINE_MAX_LEVEL
 * along u (m = 0 .. Q_U - 1) and along w (0 .. Q_W - 1): every Greville point of every
 * overlay is one of them, so the frames of a refined mask need no knot search or basis
 * per frame. The first control row (column) and the K values and derivatives. */
#define Q_U ((10 << FSP_REFINE_MAX_LEVEL) + 1)
#define Q_W ((13 << FSP_REFINE_MAX_LEVEL) + 1)
typedef tess_row tess_q;

/* The plan is this header, nu tess_row, the blocks, then per level nu ov_urow and the
 * blocks' ov_wblock, then Q_U and Q_W tess_q. Offsets, not pointers, so it may be copied. */
struct fsp_tess_plan {
    int nu, nw;
};

static size_t align8(size_t n)
{
    return (n + 7) / 8 * 8;
}

static int block_count(int nw)
{
    return (nw + LANES - 1) / LANES;
}

static size_t base_bytes(int nu, int nw)
{
    return align8(sizeof(fsp_tess_plan)) + align8((size_t)nu * sizeof(tess_row)) +
           align8((size_t)block_count(nw) * sizeof(tess_block));
}

static size_t ov_level_bytes(int nu, int nw)
{
    return align8((size_t)nu * sizeof(ov_urow)) + align8((size_t)block_count(nw) * sizeof(ov_wblock));
}

static size_t q_bytes(void)
{
    return align8((size_t)(Q_U + Q_W) * sizeof(tess_q));
}

static size_t plan_bytes(int nu, int nw)
{
    return base_bytes(nu, nw) + (size_t)FSP_REFINE_MAX_LEVEL * ov_level_bytes(nu, nw) + q_bytes();
}

/* The base basis at the lattice points: Q_U along u, then Q_W along w. */
static const tess_q *plan_q(const fsp_tess_plan *p)
{
    return (const tess_q *)(const void *)((const char *)p + plan_bytes(p->nu, p->nw) - q_bytes());
}

static const ov_urow *plan_ov_rows(const fsp_tess_plan *p, int level)
{
    return (const ov_urow *)(const void *)((const char *)p + base_bytes(p->nu, p->nw) +
                                           (size_t)(level - 1) * ov_level_bytes(p->nu, p->nw));
}

static const ov_wblock *plan_ov_blocks(const fsp_tess_plan *p, int level)
{
    return (const ov_wblock *)(const void *)((const char *)plan_ov_rows(p, level) +
                                             align8((size_t)p->nu * sizeof(ov_urow)));
}

static const tess_row *plan_rows(const fsp_tess_plan *p)
{
    return (const tess_row *)(const void *)((const char *)p + align8(sizeof *p));
}

static const tess_block *plan_blocks(const fsp_tess_plan *p)
{
    return (const tess_block *)(const void *)((const char *)plan_rows(p) +
                                              align8((size_t)p->nu * sizeof(tess_row)));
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
    tess_row *rows;
    tess_block *blocks;
    int i, k, g, l;
    const fsp_real *ku = fsp_mask_knots_u(), *kw = fsp_mask_knots_w();
    assert(plan);
    nu = side_u(nu);
    nw = side_w(nw);
    if (!grid_ok(nu, nw))
        return FSP_E_RANGE;
    if (!mem || size < plan_bytes(nu, nw) || ((uintptr_t)mem & 7u) != 0)
        return FSP_E_BUFFER;
    memset(mem, 0, plan_bytes(nu, nw));
    p->nu = nu;
    p->nw = nw;
    rows = (tess_row *)(void *)((char *)p + align8(sizeof *p));
    blocks = (tess_block *)(void *)((char *)rows + align8((size_t)nu * sizeof(tess_row)));
    for (i = 0; i < nu; i++) {
        fsp_real t = param_u(i, nu), b[2 * K];
        int span = fsp_bspline_span(ku, FSP_MASK_ROWS, K, t);
        fsp_bspline_basis(ku, K, span, t, 1, b);
        rows[i].first = span - K + 1;
        for (k = 0; k < K; k++) {
            rows[i].b[k] = (float)b[k];
            rows[i].db[k] = (float)b[K + k];
        }
    }
    for (g = 0; g < block_count(nw); g++) {
        tess_block *B = &blocks[g];
        int first[LANES] = { 0, 0, 0, 0 }, last;
        fsp_real b[LANES][2 * K];
        B->lanes = nw - LANES * g < LANES ? nw - LANES * g : LANES;
        for (l = 0; l < B->lanes; l++) {
            fsp_real t = param_w(LANES * g + l, nw);
            int span = fsp_bspline_span(kw, FSP_MASK_COLS, K, t);
            fsp_bspline_basis(kw, K, span, t, 1, b[l]);
            first[l] = span - K + 1;
            B->w[l] = (float)t;
        }
        last = first[B->lanes - 1] + K - 1; /* spans do not decrease along w */
        B->first = first[0];
        B->width = last - first[0] + 1;
        for (l = 0; l < B->lanes; l++)
            for (k = 0; k < K; k++) {
                B->c[first[l] - B->first + k][l] = (float)b[l][k];
                B->dc[first[l] - B->first + k][l] = (float)b[l][K + k];
            }
    }
    for (i = 0; i < Q_U + Q_W; i++) {
        tess_q *q = (tess_q *)(void *)plan_q(p) + i;
        int along_u = i < Q_U, span;
        fsp_real t = (fsp_real)(along_u ? i : i - Q_U) / (fsp_real)(1 << FSP_REFINE_MAX_LEVEL), b[2 * K];
        span = along_u ? fsp_bspline_span(ku, FSP_MASK_ROWS, K, t) : fsp_bspline_span(kw, FSP_MASK_COLS, K, t);
        fsp_bspline_basis(along_u ? ku : kw, K, span, t, 1, b);
        q->first = span - K + 1;
        for (k = 0; k < K; k++) {
            q->b[k] = (float)b[k];
            q->db[k] = (float)b[K + k];
        }
    }
    for (k = 1; k <= FSP_REFINE_MAX_LEVEL; k++) {
        ov_urow *orow = (ov_urow *)(void *)plan_ov_rows(p, k);
        ov_wblock *ob = (ov_wblock *)(void *)plan_ov_blocks(p, k);
        float inv_h = (float)(1 << k);
        for (i = 0; i < nu; i++)
            orow[i].g = ov_basis((float)param_u(i, nu), inv_h, 10 << k, orow[i].b, orow[i].db);
        for (g = 0; g < block_count(nw); g++) {
            ov_wblock *W = &ob[g];
            const tess_block *B = &blocks[g];
            float bb[LANES][4], dbb[LANES][4];
            int gl[LANES] = { 0, 0, 0, 0 }, j;
            for (l = 0; l < B->lanes; l++)
                gl[l] = ov_basis(B->w[l], inv_h, 13 << k, bb[l], dbb[l]);
            W->first = gl[0] - 3;
            W->width = gl[B->lanes - 1] - gl[0] + 4;
            if (W->width > OV_WINDOW) {
                W->width = 0;
                continue;
            }
            for (l = 0; l < B->lanes; l++)
                for (j = 0; j < 4; j++) {
                    W->c[gl[l] - 3 - W->first + j][l] = bb[l][j];
                    W->dc[gl[l] - 3 - W->first + j][l] = dbb[l][j];
                }
        }
    }
    *plan = p;
    return FSP_OK;
}

void fsp_tess_plan_grid(const fsp_tess_plan *plan, int *nu, int *nw)
{
    *nu = plan->nu;
    *nw = plan->nw;
}

/* ---- four floats at a time ---- */

#if defined(__GNUC__) && !defined(FSP_NO_VECTOR_EXT)
typedef float f4 __attribute__((vector_size(16)));
#define F4(x, i) ((x)[i])
static f4 f4_set(float a, float b, float c, float d)
{
    f4 r = { a, b, c, d };
    return r;
}
static f4 f4_add(f4 a, f4 b) { return a + b; }
static f4 f4_sub(f4 a, f4 b) { return a - b; }
static f4 f4_mul(f4 a, f4 b) { return a * b; }
static f4 f4_div(f4 a, f4 b) { return a / b; }
#if TESS_SSE
static f4 f4_sqrt(f4 a) { return (f4)_mm_sqrt_ps((__m128)a); }
#else
static f4 f4_sqrt(f4 a)
{
    f4 r = { sqrtf(a[0]), sqrtf(a[1]), sqrtf(a[2]), sqrtf(a[3]) };
    return r;
}
#endif
#else
typedef struct f4 { float v[4]; } f4;
#define F4(x, i) ((x).v[i])
static f4 f4_set(float a, float b, float c, float d)
{
    f4 r;
    r.v[0] = a;
    r.v[1] = b;
    r.v[2] = c;
    r.v[3] = d;
    return r;
}
#define F4_OP(name, expr) \
    static f4 name(f4 a, f4 b) \
    { \
        int i; \
        for (i = 0; i < 4; i++) \
            a.v[i] = expr; \
        return a; \
    }
F4_OP(f4_add, a.v[i] + b.v[i])
F4_OP(f4_sub, a.v[i] - b.v[i])
F4_OP(f4_mul, a.v[i] * b.v[i])
F4_OP(f4_div, a.v[i] / b.v[i])
static f4 f4_sqrt(f4 a)
{
    int i;
    for (i = 0; i < 4; i++)
        a.v[i] = sqrtf(a.v[i]);
    return a;
}
#endif

static f4 f4_splat(float a)
{
    return f4_set(a, a, a, a);
}

static f4 f4_load(const float *p)
{
    f4 r;
    memcpy(&r, p, sizeof r);
    return r;
}

/* 1 when one of the first `lanes` lanes has dS/du or dS/dw below `tiny` (squared) or a
 * normal too short to trust: |n|^2 <= 1e-4 |pu|^2 |pw|^2, that is sin(angle) <= 1e-2. */
static int f4_any_bad(f4 pu2, f4 pw2, f4 len2, float tiny, int lanes)
{
    int l, good = -1;
#if defined(__GNUC__) && !defined(FSP_NO_VECTOR_EXT)
    typedef int i4 __attribute__((vector_size(16)));
    f4 t = f4_splat(tiny);
    i4 g = (pu2 > t) & (pw2 > t) & (len2 > f4_splat(1e-4f) * pu2 * pw2);
#if TESS_SSE
    (void)l;
    good = (_mm_movemask_ps((__m128)g) | (0xf & ~((1 << lanes) - 1))) == 0xf ? -1 : 0;
#else
    for (l = 0; l < lanes; l++)
        good &= g[l];
#endif
#else
    for (l = 0; l < lanes; l++)
        good &= -((F4(pu2, l) > tiny) & (F4(pw2, l) > tiny) &
                  (F4(len2, l) > 1e-4f * F4(pu2, l) * F4(pw2, l)));
#endif
    return !good;
}

/* Four interleaved vertices from a[0..3] (x y z nx of the four) and b[0..3] (ny nz s t). */
static inline void f4_store_vertices(float *o, const f4 a[4], const f4 b[4])
{
#if TESS_SSE
    __m128 a0 = (__m128)a[0], a1 = (__m128)a[1], a2 = (__m128)a[2], a3 = (__m128)a[3];
    __m128 b0 = (__m128)b[0], b1 = (__m128)b[1], b2 = (__m128)b[2], b3 = (__m128)b[3];
    _MM_TRANSPOSE4_PS(a0, a1, a2, a3);
    _MM_TRANSPOSE4_PS(b0, b1, b2, b3);
    _mm_storeu_ps(o, a0);
    _mm_storeu_ps(o + 4, b0);
    _mm_storeu_ps(o + 8, a1);
    _mm_storeu_ps(o + 12, b1);
    _mm_storeu_ps(o + 16, a2);
    _mm_storeu_ps(o + 20, b2);
    _mm_storeu_ps(o + 24, a3);
    _mm_storeu_ps(o + 28, b3);
#else
    int l, k;
    for (l = 0; l < 4; l++)
        for (k = 0; k < 4; k++) {
            o[8 * l + k] = F4(a[k], l);
            o[8 * l + 4 + k] = F4(b[k], l);
        }
#endif
}

/* acc + a b */
static f4 f4_madd(f4 acc, f4 a, f4 b)
{
    return f4_add(acc, f4_mul(a, b));
}

/* ---- the per-frame tessellator ---- */

/* ---- the overlays, per frame ---- */

/* One level's lattice (x y z of the summed model-space control points), the functions in
 * use and where they are non-zero, and the current grid row's u-contraction: for lattice
 * column m at index m + 3, the value R0 and the u-derivative R1, x y z each, splatted to
 * all lanes (zero outside the columns in use). */
#define OV_R ((13 << FSP_REFINE_MAX_LEVEL) + 3)
typedef struct ov_frame {
    int on, mu0, mu1, mw0, mw1, row_on;
    float lo_u, hi_u, lo_w, hi_w;
    f4 d[LAT_U][LAT_W]; /* x y z 0 */
    f4 r[OV_R][6];
} ov_frame;

/* The cubic B-spline of spacing 2h as five of spacing h (the two-scale relation):
 * N_{2h, m}(t) = sum_k TWO_SCALE[k] N_{h, 2m + k}(t). */
static const float two_scale[5] = { 0.125f, 0.5f, 0.75f, 0.5f, 0.125f };
/* A level-1 row refined: 2 (13 2 - 3) + 3 functions at most. */
#define LIFT_W (2 * ((13 << 1) - 3) + 3)
/* ov_setup refines level 1 to level 2 only. */
typedef char ov_levels_are_1_or_2[FSP_REFINE_MAX_LEVEL == 2 ? 1 : -1];


/* 1 / sqrt(a) to about 1e-7: SSE's estimate and a Newton step (x (1.5 - a x^2 / 2)),
 * the division and square root elsewhere. Infinite or NaN where a is 0. */
static f4 f4_rsqrt(f4 a)
{
#if TESS_SSE
    f4 x = (f4)_mm_rsqrt_ps((__m128)a);
    return f4_mul(x, f4_sub(f4_splat(1.5f), f4_mul(f4_mul(f4_splat(0.5f), a), f4_mul(x, x))));
#else
    return f4_div(f4_splat(1.0f), f4_sqrt(a));
#endif
}

/* Most free control points in one row of an overlay, and that rounded up to lanes. */
#define OV_COLS ((13 << FSP_REFINE_MAX_LEVEL) - 3)
#define OV_COLS4 ((OV_COLS + LANES - 1) / LANES * LANES)

/* One control row of an overlay, struct of arrays: the base's partials su and sw at the
 * Greville points and the offsets o (e1 e2 n) in; the model-space points d out. */
typedef struct ov_points {
    float su[3][OV_COLS4], sw[3][OV_COLS4], o[3][OV_COLS4], d[3][OV_COLS4];
} ov_points;

/* The model-space control points D = o1 e1 + o2 e2 + o3 n of points 0 .. n - 1 of P, in
 * float, four at a time (refine.h's frame: e1 = su / |su|, n = su x sw / |su x sw|,
 * e2 = n x e1). Returns 1 when some point's frame has a direction float cannot give (a
 * partial below `tiny` squared, or su and sw within sin 1e-2 of parallel: the rule of
 * the vertices' normals), for the caller to find and resolve in double. */
static int ov_world(ov_points *P, int n, float tiny)
{
    int j, bad = 0;
    for (j = 0; j < n; j += LANES) {
        f4 ux = f4_load(P->su[0] + j), uy = f4_load(P->su[1] + j), uz = f4_load(P->su[2] + j);
        f4 wx = f4_load(P->sw[0] + j), wy = f4_load(P->sw[1] + j), wz = f4_load(P->sw[2] + j);
        f4 nx = f4_sub(f4_mul(uy, wz), f4_mul(uz, wy));
        f4 ny = f4_sub(f4_mul(uz, wx), f4_mul(ux, wz));
        f4 nz = f4_sub(f4_mul(ux, wy), f4_mul(uy, wx));
        f4 su2 = f4_madd(f4_madd(f4_mul(ux, ux), uy, uy), uz, uz);
        f4 sw2 = f4_madd(f4_madd(f4_mul(wx, wx), wy, wy), wz, wz);
        f4 n2 = f4_madd(f4_madd(f4_mul(nx, nx), ny, ny), nz, nz);
        f4 iu = f4_rsqrt(su2), in = f4_rsqrt(n2);
        /* e1 = su iu, n = (nx ny nz) in, e2 = n x e1 = (n x su) in iu */
        f4 o1 = f4_mul(f4_load(P->o[0] + j), iu), o2 = f4_mul(f4_mul(f4_load(P->o[1] + j), iu), in);
        f4 o3 = f4_mul(f4_load(P->o[2] + j), in);
        f4 d;
        bad |= f4_any_bad(su2, sw2, n2, tiny, n - j < LANES ? n - j : LANES);
        d = f4_madd(f4_madd(f4_mul(o1, ux), o2, f4_sub(f4_mul(ny, uz), f4_mul(nz, uy))), o3, nx);
        memcpy(P->d[0] + j, &d, sizeof d);
        d = f4_madd(f4_madd(f4_mul(o1, uy), o2, f4_sub(f4_mul(nz, ux), f4_mul(nx, uz))), o3, ny);
        memcpy(P->d[1] + j, &d, sizeof d);
        d = f4_madd(f4_madd(f4_mul(o1, uz), o2, f4_sub(f4_mul(nx, uy), f4_mul(ny, ux))), o3, nz);
        memcpy(P->d[2] + j, &d, sizeof d);
    }
    return bad;
}

/* Resolves the overlays and sums them on the lattice of the finest level any of them has
 * (coarser ones refined by the two-scale relation: one pass per row and block however
 * many overlays and levels). The frames come separably from the float net p0 (x y z s of
 * each control point) and the plan's base basis at the lattice points q: per control row
 * of an overlay the net contracted along u once, per control point 4 taps along w; in
 * float, as the vertices are, and in double (fsp_refine_frame) where float cannot give
 * the frame. Returns that level. */
static int ov_setup(ov_frame *v, const fsp_mask *mask, const tess_q *q,
                    const f4 p0[FSP_MASK_ROWS][FSP_MASK_COLS], float tiny)
{
    const int ML = FSP_REFINE_MAX_LEVEL;
    const tess_q *qu = q, *qw = q + Q_U;
    /* a level-1 overlay's control points refined along w to level 2 */
    f4 lift[(10 << 1) - 3][LIFT_W];
    ov_points P;
    int L = 1, k, i, j, a, b, c, bad;
    for (k = 0; k < mask->noverlays; k++)
        L = mask->overlays[k].level > L ? mask->overlays[k].level : L;
    v->on = 1;
    v->row_on = 0;
    v->mu0 = v->mw0 = 1 << 30;
    v->mu1 = v->mw1 = -1;
    for (k = 0; k < mask->noverlays; k++) {
        const fsp_overlay *o = &mask->overlays[k];
        int sh = L - o->level, span = (1 << sh) - 1;
        int mu = (o->u0 << L), mw = (o->w0 << L);
        int ru = ((o->u1 - o->u0) << L) - 3, rw = ((o->w1 - o->w0) << L) - 3;
        (void)span;
        v->mu0 = mu < v->mu0 ? mu : v->mu0;
        v->mw0 = mw < v->mw0 ? mw : v->mw0;
        v->mu1 = mu + ru - 1 > v->mu1 ? mu + ru - 1 : v->mu1;
        v->mw1 = mw + rw - 1 > v->mw1 ? mw + rw - 1 : v->mw1;
    }
    for (i = v->mu0; i <= v->mu1; i++)
        memset(v->d[i] + v->mw0, 0, sizeof(f4) * (size_t)(v->mw1 - v->mw0 + 1));
    memset(v->r, 0, sizeof v->r);
    {
        float h = 1.0f / (float)(1 << L);
        v->lo_u = (float)v->mu0 * h;
        v->hi_u = (float)(v->mu1 + 4) * h;
        v->lo_w = (float)v->mw0 * h;
        v->hi_w = (float)(v->mw1 + 4) * h;
    }
    for (k = 0; k < mask->noverlays; k++) {
        const fsp_overlay *o = &mask->overlays[k];
        int mu = o->u0 << o->level, mw = o->w0 << o->level, sh = ML - o->level;
        const tess_q *w_first = qw + (o->w0 << ML) + (2 << sh), *w_last = w_first + ((o->cols - 1) << sh);
        int c0 = w_first->first, c1 = w_last->first + K - 1;
        if (o->level != L)
            for (i = 0; i < o->rows; i++)
                memset(lift[i], 0, sizeof(f4) * (size_t)(2 * o->cols + 3));
        for (i = 0; i < o->rows; i++) {
            /* the net along u at the row's Greville value: A values, Au u-derivatives */
            const tess_q *R = qu + (o->u0 << ML) + ((i + 2) << sh);
            f4 A[FSP_MASK_COLS], Au[FSP_MASK_COLS];
            for (c = c0; c <= c1; c++) {
                f4 s0 = f4_mul(f4_splat(R->b[0]), p0[R->first][c]);
                f4 s1 = f4_mul(f4_splat(R->db[0]), p0[R->first][c]);
                for (a = 1; a < K; a++) {
                    s0 = f4_madd(s0, f4_splat(R->b[a]), p0[R->first + a][c]);
                    s1 = f4_madd(s1, f4_splat(R->db[a]), p0[R->first + a][c]);
                }
                A[c] = s0;
                Au[c] = s1;
            }
            for (j = 0; j < o->cols; j++) {
                const tess_q *W = w_first + (j << sh);
                const fsp_real *oo = mask->ocp[o->first + i * o->cols + j];
                f4 su = f4_mul(f4_splat(W->b[0]), Au[W->first]), sw = f4_mul(f4_splat(W->db[0]), A[W->first]);
                for (b = 1; b < K; b++) {
                    su = f4_madd(su, f4_splat(W->b[b]), Au[W->first + b]);
                    sw = f4_madd(sw, f4_splat(W->db[b]), A[W->first + b]);
                }
                for (c = 0; c < 3; c++) {
                    P.su[c][j] = F4(su, c);
                    P.sw[c][j] = F4(sw, c);
                    P.o[c][j] = (float)oo[c];
                }
            }
            for (j = o->cols; j % LANES; j++) /* a benign frame in the lanes past the row */
                for (c = 0; c < 3; c++) {
                    P.su[c][j] = c == 0 ? 1.0f : 0.0f;
                    P.sw[c][j] = c == 1 ? 1.0f : 0.0f;
                    P.o[c][j] = 0.0f;
                }
            bad = ov_world(&P, o->cols, tiny);
            for (j = 0; j < o->cols; j++) {
                f4 dq = f4_set(P.d[0][j], P.d[1][j], P.d[2][j], 0.0f);
                if (bad) {
                    float su2 = 0, sw2 = 0, n2, n[3];
                    for (c = 0; c < 3; c++) {
                        su2 += P.su[c][j] * P.su[c][j];
                        sw2 += P.sw[c][j] * P.sw[c][j];
                    }
                    n[0] = P.su[1][j] * P.sw[2][j] - P.su[2][j] * P.sw[1][j];
                    n[1] = P.su[2][j] * P.sw[0][j] - P.su[0][j] * P.sw[2][j];
                    n[2] = P.su[0][j] * P.sw[1][j] - P.su[1][j] * P.sw[0][j];
                    n2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
                    if (!(su2 > tiny && sw2 > tiny && n2 > 1e-4f * su2 * sw2)) {
                        const fsp_real *oo = mask->ocp[o->first + i * o->cols + j];
                        fsp_real gu, gw, f[3][3];
                        fsp_refine_greville(o, i, j, &gu, &gw);
                        fsp_refine_frame(mask, gu, gw, f);
                        dq = f4_set((float)(oo[0] * f[0][0] + oo[1] * f[1][0] + oo[2] * f[2][0]),
                                    (float)(oo[0] * f[0][1] + oo[1] * f[1][1] + oo[2] * f[2][1]),
                                    (float)(oo[0] * f[0][2] + oo[1] * f[1][2] + oo[2] * f[2][2]), 0.0f);
                    }
                }
                if (o->level == L)
                    v->d[mu + i][mw + j] = f4_add(v->d[mu + i][mw + j], dq);
                else /* refined along w now, along u below */
                    for (b = 0; b < 5; b++)
                        lift[i][2 * j + b] = f4_madd(lift[i][2 * j + b], f4_splat(two_scale[b]), dq);
            }
        }
        if (o->level != L) /* a level-1 overlay on the level-2 lattice (FSP_REFINE_MAX_LEVEL is 2) */
            for (i = 0; i < o->rows; i++)
                for (a = 0; a < 5; a++) {
                    f4 t = f4_splat(two_scale[a]), *row = v->d[2 * (mu + i) + a] + 2 * mw;
                    for (j = 0; j < 2 * o->cols + 3; j++)
                        row[j] = f4_madd(row[j], t, lift[i][j]);
                }
    }
    return L;
}

/* The u-contraction of the lattice at grid row R (u): r[m + 3] of each lattice column m
 * in use, splatted. */
static void ov_row_setup(ov_frame *v, const ov_urow *R, float u)
{
    int a0, a1, a, m, c;
    f4 b[4], db[4];
    v->row_on = u >= v->lo_u && u <= v->hi_u;
    if (!v->row_on)
        return;
    a0 = v->mu0 - (R->g - 3) > 0 ? v->mu0 - (R->g - 3) : 0;
    a1 = v->mu1 - (R->g - 3) < 3 ? v->mu1 - (R->g - 3) : 3;
    for (a = 0; a < 4; a++) {
        b[a] = f4_splat(a >= a0 && a <= a1 ? R->b[a] : 0.0f);
        db[a] = f4_splat(a >= a0 && a <= a1 ? R->db[a] : 0.0f);
    }
    if (a0 == 0 && a1 == 3) {
        const f4 *q0 = v->d[R->g - 3], *q1 = v->d[R->g - 2], *q2 = v->d[R->g - 1], *q3 = v->d[R->g];
        for (m = v->mw0; m <= v->mw1; m++) {
            f4 s0 = f4_madd(f4_madd(f4_madd(f4_mul(b[0], q0[m]), b[1], q1[m]), b[2], q2[m]), b[3], q3[m]);
            f4 s1 = f4_madd(f4_madd(f4_madd(f4_mul(db[0], q0[m]), db[1], q1[m]), db[2], q2[m]), db[3], q3[m]);
            for (c = 0; c < 3; c++) {
                v->r[m + 3][c] = f4_splat(F4(s0, c));
                v->r[m + 3][3 + c] = f4_splat(F4(s1, c));
            }
        }
        return;
    }
    for (m = v->mw0; m <= v->mw1; m++) {
        f4 s0 = f4_splat(0.0f), s1 = s0;
        for (a = a0; a <= a1; a++) {
            f4 q = v->d[R->g - 3 + a][m];
            s0 = f4_madd(s0, b[a], q);
            s1 = f4_madd(s1, db[a], q);
        }
        for (c = 0; c < 3; c++) {
            v->r[m + 3][c] = f4_splat(F4(s0, c));
            v->r[m + 3][3 + c] = f4_splat(F4(s1, c));
        }
    }
}

/* Adds the overlays' offset and partials to a block's accumulators acc (x y z, d/du,
 * d/dw) lane by lane, where the block's window of lattice columns is wider than the plan
 * keeps (OV_WINDOW: only on coarse grids). Out of line, so the plain mask's loop keeps
 * its registers. */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static void ov_block_lanes(f4 acc[9], const ov_frame *o, const tess_block *B, int L)
{
    int l;
    for (l = 0; l < B->lanes; l++) {
        float bb[4], dbb[4], o9[9] = { 0, 0, 0, 0, 0, 0, 0, 0, 0 };
        int gw = ov_basis(B->w[l], (float)(1 << L), 13 << L, bb, dbb), a, e;
        for (a = 0; a < 4; a++)
            for (e = 0; e < 3; e++) {
                const f4 *q = o->r[gw + a];
                o9[e] += bb[a] * F4(q[e], 0);
                o9[3 + e] += bb[a] * F4(q[3 + e], 0);
                o9[6 + e] += dbb[a] * F4(q[e], 0);
            }
        for (e = 0; e < 9; e++)
            F4(acc[e], l) += o9[e];
    }
}

/* What one grid row gives each control column, each value in all four lanes:
 * x y z s t, then dx/du dy/du dz/du. */
#define ROW_VALUES 8
/* Blocks contracted before their normals are normalised, and what is kept of each. */
#define CHUNK 16
enum { V_X, V_Y, V_Z, V_S, V_T, V_NX, V_NY, V_NZ, V_PU2, V_PW2, V_LEN2, VALUES };

fsp_result fsp_tess_run(const fsp_tess_plan *plan, const fsp_mask *mask,
                        const fsp_tess_buffers *out)
{
    /* The net as float: p0 = (x, y, z, s), p1 = (t, x, y, z) of each control point. */
    f4 p0[FSP_MASK_ROWS][FSP_MASK_COLS], p1[FSP_MASK_ROWS][FSP_MASK_COLS];
    const tess_row *rows;
    const tess_block *blocks;
    int i, c, k, r, l, g, g0, nw;
    fsp_real size2 = 0;
    float tiny;
    ov_frame ov;
    int ovl = 0; /* the overlays' lattice level; 0: none */
    const ov_urow *ov_rows = NULL;
    int ov_g0 = -1, ov_g1 = -2, ov_row = 0;
    const ov_wblock *ov_blocks = NULL;
    assert(plan && mask && out);
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++) {
            const fsp_real *q = mask->cp[r][c];
            float x = (float)q[0], y = (float)q[1], z = (float)q[2];
            fsp_real q2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2];
            for (k = 0; k < FSP_MASK_DIM; k++)
                if (!isfinite(q[k]))
                    return FSP_E_NOT_FINITE;
            size2 = q2 > size2 ? q2 : size2;
            p0[r][c] = f4_set(x, y, z, (float)q[3]);
            p1[r][c] = f4_set((float)q[4], x, y, z);
        }
    /* A derivative below 1e-5 of the largest coordinate per parameter unit is taken as
     * zero: a collapsed row or column, where float rounding alone (about 1e-7 of the
     * coordinates) would set the direction. */
    tiny = (float)(1e-10 * size2);
    for (k = 0, c = fsp_refine_cp_count(mask); k < c; k++)
        if (!isfinite(mask->ocp[k][0]) || !isfinite(mask->ocp[k][1]) || !isfinite(mask->ocp[k][2]))
            return FSP_E_NOT_FINITE;
    ov.row_on = 0;
    if (mask->noverlays) {
        ovl = ov_setup(&ov, mask, plan_q(plan), (const f4(*)[FSP_MASK_COLS])p0, tiny);
        ov_rows = plan_ov_rows(plan, ovl);
        ov_blocks = plan_ov_blocks(plan, ovl);
        /* the blocks with a lane inside the overlays' columns: ov_g0 .. ov_g1 */
        for (g = 0; g < block_count(plan->nw); g++) {
            const tess_block *B = &plan_blocks(plan)[g];
            if (B->w[B->lanes - 1] >= ov.lo_w && B->w[0] <= ov.hi_w) {
                ov_g0 = ov_g0 < 0 ? g : ov_g0;
                ov_g1 = g;
            }
        }
    }
    nw = plan->nw;
    rows = plan_rows(plan);
    blocks = plan_blocks(plan);
    for (i = 0; i < plan->nu; i++) {
        /* Contract along u: rs[d][c] holds value d of column c at u_i in all lanes. */
        f4 rs[ROW_VALUES * FSP_MASK_COLS];
        const tess_row *R = &rows[i];
        f4 b0[K], b1[K];
        float u = (float)param_u(i, plan->nu);
        size_t row0 = (size_t)i * (size_t)nw;
        for (k = 0; k < K; k++) {
            b0[k] = f4_splat(R->b[k]);
            b1[k] = f4_set(R->b[k], R->db[k], R->db[k], R->db[k]);
        }
        if (ovl) {
            ov_row_setup(&ov, &ov_rows[i], u);
            ov_row = ov.row_on;
        }
        for (c = 0; c < FSP_MASK_COLS; c++) {
            const int r0 = R->first;
            f4 a0 = f4_mul(b0[0], p0[r0][c]), a1 = f4_mul(b1[0], p1[r0][c]);
            a0 = f4_madd(a0, b0[1], p0[r0 + 1][c]);
            a1 = f4_madd(a1, b1[1], p1[r0 + 1][c]);
            a0 = f4_madd(a0, b0[2], p0[r0 + 2][c]);
            a1 = f4_madd(a1, b1[2], p1[r0 + 2][c]);
            a0 = f4_madd(a0, b0[3], p0[r0 + 3][c]);
            a1 = f4_madd(a1, b1[3], p1[r0 + 3][c]);
            rs[0 * FSP_MASK_COLS + c] = f4_splat(F4(a0, 0));
            rs[1 * FSP_MASK_COLS + c] = f4_splat(F4(a0, 1));
            rs[2 * FSP_MASK_COLS + c] = f4_splat(F4(a0, 2));
            rs[3 * FSP_MASK_COLS + c] = f4_splat(F4(a0, 3));
            rs[4 * FSP_MASK_COLS + c] = f4_splat(F4(a1, 0));
            rs[5 * FSP_MASK_COLS + c] = f4_splat(F4(a1, 1));
            rs[6 * FSP_MASK_COLS + c] = f4_splat(F4(a1, 2));
            rs[7 * FSP_MASK_COLS + c] = f4_splat(F4(a1, 3));
        }
        for (g0 = 0; g0 < block_count(nw); g0 += CHUNK) {
            /* Contract along w, four vertices a step, for up to CHUNK blocks; then the
             * normals' lengths, whose square roots and divisions are independent so. */
            f4 v[CHUNK][VALUES];
            int gn = block_count(nw) - g0 < CHUNK ? block_count(nw) - g0 : CHUNK;
            for (g = 0; g < gn; g++) {
                const tess_block *B = &blocks[g0 + g];
                f4 x = f4_splat(0), y = x, z = x, ts = x, tt = x, ux = x, uy = x, uz = x,
                   wx = x, wy = x, wz = x;
/* One column of the block's window: its value e and derivative de for each vertex. */
#define TAP(k)                                                  \
    do {                                                        \
        const f4 *q = rs + B->first + (k), e = f4_load(B->c[k]), \
                 de = f4_load(B->dc[k]);                        \
        x = f4_madd(x, e, q[0 * FSP_MASK_COLS]);                \
        y = f4_madd(y, e, q[1 * FSP_MASK_COLS]);                \
        z = f4_madd(z, e, q[2 * FSP_MASK_COLS]);                \
        ts = f4_madd(ts, e, q[3 * FSP_MASK_COLS]);              \
        tt = f4_madd(tt, e, q[4 * FSP_MASK_COLS]);              \
        ux = f4_madd(ux, e, q[5 * FSP_MASK_COLS]);              \
        uy = f4_madd(uy, e, q[6 * FSP_MASK_COLS]);              \
        uz = f4_madd(uz, e, q[7 * FSP_MASK_COLS]);              \
        wx = f4_madd(wx, de, q[0 * FSP_MASK_COLS]);             \
        wy = f4_madd(wy, de, q[1 * FSP_MASK_COLS]);             \
        wz = f4_madd(wz, de, q[2 * FSP_MASK_COLS]);             \
    } while (0)
                for (k = 0; k + 1 < B->width; k += 2) {
                    TAP(k);
                    TAP(k + 1);
                }
                if (k < B->width)
                    TAP(k);
#undef TAP
                if (ov_row && g0 + g >= ov_g0 && g0 + g <= ov_g1) {
                    const ov_wblock *W = &ov_blocks[g0 + g];
                    if (W->width) {
                        /* the overlays through the block's window of lattice columns */
#define OV_TAP(k)                                                             \
    do {                                                                      \
        const f4 *q = ov.r[W->first + (k) + 3], e = f4_load(W->c[k]),         \
                 de = f4_load(W->dc[k]);                                      \
        x = f4_madd(x, e, q[0]);                                              \
        y = f4_madd(y, e, q[1]);                                              \
        z = f4_madd(z, e, q[2]);                                              \
        ux = f4_madd(ux, e, q[3]);                                            \
        uy = f4_madd(uy, e, q[4]);                                            \
        uz = f4_madd(uz, e, q[5]);                                            \
        wx = f4_madd(wx, de, q[0]);                                           \
        wy = f4_madd(wy, de, q[1]);                                           \
        wz = f4_madd(wz, de, q[2]);                                           \
    } while (0)
                        for (k = 0; k + 1 < W->width; k += 2) {
                            OV_TAP(k);
                            OV_TAP(k + 1);
                        }
                        if (k < W->width)
                            OV_TAP(k);
#undef OV_TAP
                    } else {
                        f4 acc[9];
                        acc[0] = x;
                        acc[1] = y;
                        acc[2] = z;
                        acc[3] = ux;
                        acc[4] = uy;
                        acc[5] = uz;
                        acc[6] = wx;
                        acc[7] = wy;
                        acc[8] = wz;
                        ov_block_lanes(acc, &ov, B, ovl);
                        x = acc[0];
                        y = acc[1];
                        z = acc[2];
                        ux = acc[3];
                        uy = acc[4];
                        uz = acc[5];
                        wx = acc[6];
                        wy = acc[7];
                        wz = acc[8];
                    }
                }
                v[g][V_X] = x;
                v[g][V_Y] = y;
                v[g][V_Z] = z;
                v[g][V_S] = ts;
                v[g][V_T] = tt;
                v[g][V_NX] = f4_sub(f4_mul(uy, wz), f4_mul(uz, wy));
                v[g][V_NY] = f4_sub(f4_mul(uz, wx), f4_mul(ux, wz));
                v[g][V_NZ] = f4_sub(f4_mul(ux, wy), f4_mul(uy, wx));
                v[g][V_PU2] = f4_madd(f4_madd(f4_mul(ux, ux), uy, uy), uz, uz);
                v[g][V_PW2] = f4_madd(f4_madd(f4_mul(wx, wx), wy, wy), wz, wz);
            }
            for (g = 0; g < gn; g++) {
                f4 nx = v[g][V_NX], ny = v[g][V_NY], nz = v[g][V_NZ];
                f4 len2 = f4_madd(f4_madd(f4_mul(nx, nx), ny, ny), nz, nz);
                f4 inv = f4_div(f4_splat(1.0f), f4_sqrt(len2));
                v[g][V_LEN2] = len2;
                v[g][V_NX] = f4_mul(nx, inv);
                v[g][V_NY] = f4_mul(ny, inv);
                v[g][V_NZ] = f4_mul(nz, inv);
            }
            for (g = 0; g < gn; g++) {
                const tess_block *B = &blocks[g0 + g];
                const f4 *q = v[g];
                size_t v0 = row0 + (size_t)(LANES * (g0 + g));
                int bad = f4_any_bad(q[V_PU2], q[V_PW2], q[V_LEN2], tiny, B->lanes);
                if (!bad && out->vertices) {
                    /* The common case: four good normals, stored four vertices a step. */
                    f4 a[4], b[4];
                    a[0] = q[V_X];
                    a[1] = q[V_Y];
                    a[2] = q[V_Z];
                    a[3] = q[V_NX];
                    b[0] = q[V_NY];
                    b[1] = q[V_NZ];
                    b[2] = q[V_S];
                    b[3] = q[V_T];
                    if (B->lanes == LANES) {
                        f4_store_vertices(out->vertices + (size_t)FSP_TESS_VERTEX_FLOATS * v0, a, b);
                    } else {
                        float tmp[LANES * FSP_TESS_VERTEX_FLOATS];
                        f4_store_vertices(tmp, a, b);
                        memcpy(out->vertices + (size_t)FSP_TESS_VERTEX_FLOATS * v0, tmp,
                               (size_t)B->lanes * FSP_TESS_VERTEX_FLOATS * sizeof(float));
                    }
                    if (!out->positions && !out->normals && !out->texcoords && !out->params)
                        continue;
                }
                for (l = 0; l < B->lanes; l++) {
                    size_t vi = v0 + (size_t)l;
                    float n[3], px = F4(q[V_X], l), py = F4(q[V_Y], l), pz = F4(q[V_Z], l),
                          ts = F4(q[V_S], l), tt = F4(q[V_T], l);
                    float pu2 = F4(q[V_PU2], l), pw2 = F4(q[V_PW2], l);
                    /* |n| = |pu| |pw| sin(angle): below sin 1e-2 float rounding could
                     * turn it. */
                    if (!bad || (pu2 > tiny && pw2 > tiny && F4(q[V_LEN2], l) > 1e-4f * pu2 * pw2)) {
                        n[0] = F4(q[V_NX], l);
                        n[1] = F4(q[V_NY], l);
                        n[2] = F4(q[V_NZ], l);
                    } else {
                        fsp_real nd[3], ud = param_u(i, plan->nu),
                                    wd = param_w(LANES * (g0 + g) + l, nw);
                        mask_normal(mask, size2, ud, wd, NULL, NULL, nd);
                        n[0] = (float)nd[0];
                        n[1] = (float)nd[1];
                        n[2] = (float)nd[2];
                    }
                    if (out->vertices && bad) {
                        float *o = out->vertices + (size_t)FSP_TESS_VERTEX_FLOATS * vi;
                        o[0] = px;
                        o[1] = py;
                        o[2] = pz;
                        o[3] = n[0];
                        o[4] = n[1];
                        o[5] = n[2];
                        o[6] = ts;
                        o[7] = tt;
                    }
                    if (out->positions) {
                        out->positions[3 * vi] = px;
                        out->positions[3 * vi + 1] = py;
                        out->positions[3 * vi + 2] = pz;
                    }
                    if (out->normals) {
                        out->normals[3 * vi] = n[0];
                        out->normals[3 * vi + 1] = n[1];
                        out->normals[3 * vi + 2] = n[2];
                    }
                    if (out->texcoords) {
                        out->texcoords[2 * vi] = ts;
                        out->texcoords[2 * vi + 1] = tt;
                    }
                    if (out->params) {
                        out->params[2 * vi] = u;
                        out->params[2 * vi + 1] = B->w[l];
                    }
                }
            }
        }
    }
    return FSP_OK;
}
