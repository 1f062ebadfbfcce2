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

#include "facespline/tess.h"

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

/* The plan is this header, nu tess_row, then the blocks. Offsets, not pointers, so it may
 * be copied. */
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

static size_t plan_bytes(int nu, int nw)
{
    return align8(sizeof(fsp_tess_plan)) + align8((size_t)nu * sizeof(tess_row)) +
           (size_t)block_count(nw) * sizeof(tess_block);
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
    fsp_surface s;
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
    nw = plan->nw;
    rows = plan_rows(plan);
    blocks = plan_blocks(plan);
    fsp_mask_surface(mask, &s);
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
                        if (!fsp_surface_normal(&s, ud, wd, nd))
                            collapsed_normal(&s, ud, wd, nd);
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
