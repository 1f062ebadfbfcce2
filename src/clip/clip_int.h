/* src/clip/clip_int.h — what the rooms of the clip module share (see
 * include/facespline/clip.h for the contract).
 *
 *   build.c          workspace layout, fsp_clip_build in its steps, the direction map
 *   exact.c          floating-point expansions and the exact Cyrus–Beck (the reference)
 *   bounds.c         the error bounds every fast method certifies its answer with
 *   cb_scalar.c      Cyrus–Beck, the textbook loop
 *   simd.c           fsp_clip_cyrus_beck_simd: the choice of path
 *   simd_portable.c  its portable path (vector extensions, or plain C)
 *   simd_x86.c       its AVX2 and AVX-512 paths, and the CPU checks
 *   dual.c           the dual-plane methods, and the two planes through a line
 *   walk.c           the walk over facet adjacency, entry and exit
 *   batch.c          many lines a call, and dispatching by method (batch_across.h and
 *                    batch_div.h: its kernels across lines)
 *
 * Every fast method works in double precision and proves its answer with error bounds
 * (`fspi_clip_qbounds`); a query too close to call is handed to fspi_clip_exact_query(),
 * Cyrus–Beck over floating-point expansions (Shewchuk's two-sum / two-product), so all
 * methods agree with the exact definition of a hit. */
#ifndef FSP_CLIP_INT_H
#define FSP_CLIP_INT_H

#include <assert.h>
#include <float.h>
#include <math.h>

#include "facespline/clip.h"

#if defined(__GNUC__) && defined(__x86_64__) && !defined(FSP_NO_AVX2)
#define FSPI_CLIP_X86 1
#else
#define FSPI_CLIP_X86 0
#endif

/* The AVX-512 paths end with this: zmm16..31 cleared and vzeroupper, since dirty upper
 * state slows the caller's SSE code that follows (simd_x86.c, batch.c). */
#define FSPI_CLIP_ZMM_CLEAR_ASM \
    "vpxord %%zmm16, %%zmm16, %%zmm16\n\tvpxord %%zmm17, %%zmm17, %%zmm17\n\t" \
    "vpxord %%zmm18, %%zmm18, %%zmm18\n\tvpxord %%zmm19, %%zmm19, %%zmm19\n\t" \
    "vpxord %%zmm20, %%zmm20, %%zmm20\n\tvpxord %%zmm21, %%zmm21, %%zmm21\n\t" \
    "vpxord %%zmm22, %%zmm22, %%zmm22\n\tvpxord %%zmm23, %%zmm23, %%zmm23\n\t" \
    "vpxord %%zmm24, %%zmm24, %%zmm24\n\tvpxord %%zmm25, %%zmm25, %%zmm25\n\t" \
    "vpxord %%zmm26, %%zmm26, %%zmm26\n\tvpxord %%zmm27, %%zmm27, %%zmm27\n\t" \
    "vpxord %%zmm28, %%zmm28, %%zmm28\n\tvpxord %%zmm29, %%zmm29, %%zmm29\n\t" \
    "vpxord %%zmm30, %%zmm30, %%zmm30\n\tvpxord %%zmm31, %%zmm31, %%zmm31\n\t" \
    "vzeroupper"

/* |b| = |n · s| below BETA * |s|_1 counts as "near parallel" to a facet plane. */
#define FSPI_CLIP_BETA (1.0 / 1048576.0)
#define FSPI_CLIP_UNIT (DBL_EPSILON * 0.5)

struct fsp_clip_poly {
    int nv, nf, ni, nf4, cmk;
    fsp_real *nx, *ny, *nz, *nd; /* unit planes, structure of arrays, padded */
    fsp_real *pl;                /* the same planes as nx ny nz d per facet */
    fsp_real *vx, *vy, *vz;      /* vertices */
    int *fstart, *fv;            /* facet loops */
    int *twin;                   /* corner of the opposite half-edge */
    int *cfacet;                 /* facet of each corner */
    int *vcorner;                /* a corner leaving each vertex, -1 when unused */
    int *cmap;                   /* direction map: 6 cmk^2 cells, each the facet (walk index)
                                  * the ray from c through the cell's centre leaves by: the
                                  * walk's starts */
    fsp_real *wpl;               /* the planes again, in the walk's order (Morton order of
                                  * the facets' centroids) */
    int *wstart, *wadj;          /* each walk facet's neighbours across its edges, in loop
                                  * order: wadj[wstart[i] .. wstart[i + 1]) */
    int *wid;                    /* the caller's index of each walk facet */
    unsigned char *wflat;        /* 1 where the edge of wadj[k] is flat: the two facets
                                  * (nearly) coplanar, which the plane tests cannot tell
                                  * apart there (a line too close to call at such an edge
                                  * goes to the SIMD Cyrus–Beck, not the exact path) */
    int flat_many;               /* an eighth of the edges or more flat (a mesh's triangles
                                  * in a box's or a cylinder's faces): fsp_clip_walk runs
                                  * the SIMD Cyrus–Beck for every line */
    fsp_real ninv[3];            /* 1 / the half extents of the box: the direction map's scale */
    fsp_real nradius;            /* the vertices' largest distance from c, so scaled */
    fsp_real *va;                /* vertices again as x y z 0, for the dual-plane methods */
    int *cnext;                  /* the next corner in the facet loop */
    fsp_real c[3], radius;       /* bounding sphere of the vertices */
    fsp_real blo[3], bhi[3];     /* their bounding box, widened like the sphere */
    fsp_real g[3];               /* vertex centroid: strictly inside */
    fsp_real dmax;               /* max |d| */
    fsp_real vmax1;              /* max |v|_1 */
    fsp_real delta;              /* margin of the vertex-based decisions */
    fsp_real ath0, ath1;         /* make_bounds()'s ath = ath0 + ath1 |p|_1 */
    fsp_real gap0, gap1;         /* ... and gap |s|_1 <= gap0 + gap1 |p|_1 (AVX-512 path) */
    int nf8;                     /* nf rounded up to a multiple of 8: the AVX-512 blocks */
    int avx2, avx512;            /* the CPU's paths, checked once, at build */

};

/* ---------------------------------------------------------------- build.c */

/* The direction map's cell of direction d (not 0). */
int fspi_clip_cmap_cell(const fsp_clip_poly *P, const double d[3]);

/* ---------------------------------------------------------------- exact.c */

/* Cyrus–Beck with exact decisions: the answer of the definition, for any line. */
int fspi_clip_exact_query(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L);

/* Fills *res with a miss; returns 0. */
int fspi_clip_miss(fsp_clip_result *res);

/* --------------------------------------------------------------- bounds.c */

typedef struct fspi_clip_qbounds {
    double bth;  /* |b| below this: near parallel */
    double ath;  /* ... and |a| below this too: the plane may decide, hand to exact */
    double gap;  /* an interval shorter than this (or a miss by less) is too close */
} fspi_clip_qbounds;

void fspi_clip_make_bounds(fspi_clip_qbounds *q, const fsp_clip_poly *P, const fsp_clip_line *L);

/* The common end of every method: the entry plane je at te and the exit plane jx at tx
 * (from double arithmetic), clamped to [t0, t1]; certified or handed to exact. */
int fspi_clip_finish(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                     const fspi_clip_qbounds *q, double te, int je, double tx, int jx);

/* The same, given |n · s| of the two planes (be, bx): no plane read again. */
int fspi_clip_finish_b(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                       const fspi_clip_qbounds *q, double te, int je, double be, double tx,
                       int jx, double bx);

/* Certified miss when the query stays outside the bounding box. */
int fspi_clip_outside_box(const fsp_clip_poly *P, const fsp_clip_line *L);

/* Certified miss when the query stays outside the bounding sphere. Inline: the batches
 * test every line with it (batch.c). */
static inline int fspi_clip_outside_sphere(const fsp_clip_poly *P, const fsp_clip_line *L)
{
    double w[3], ss, ws, ww, r2;
    int i;
    ss = L->s[0] * L->s[0] + L->s[1] * L->s[1] + L->s[2] * L->s[2];
    for (i = 0; i < 3; i++)
        w[i] = P->c[i] - L->p[i];
    ws = w[0] * L->s[0] + w[1] * L->s[1] + w[2] * L->s[2];
    ww = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    r2 = P->radius * P->radius * (1 + 1e-6);
    if (L->t0 == -INFINITY && L->t1 == INFINITY) /* |w x s|^2 > r^2 |s|^2, no division */
        return ww * ss - ws * ws > r2 * ss + 16 * FSPI_CLIP_UNIT * ww * ss;
    {
        double tc = ws / ss, d2 = 0;
        if (tc < L->t0)
            tc = L->t0;
        if (tc > L->t1)
            tc = L->t1;
        for (i = 0; i < 3; i++) {
            double e = L->p[i] + tc * L->s[i] - P->c[i];
            d2 += e * e;
        }
        return d2 > r2 * (1 + 1e-6) + 16 * FSPI_CLIP_UNIT * (ww + tc * tc * ss);
    }
}

static inline int fspi_clip_is_point(const fsp_clip_line *L)
{
    return L->s[0] == 0 && L->s[1] == 0 && L->s[2] == 0;
}

/* The line contract of clip.h, as asserts. */
static inline void fspi_clip_check_line(const fsp_clip_line *L)
{
    assert(L && isfinite(L->p[0]) && isfinite(L->p[1]) && isfinite(L->p[2]));
    assert(isfinite(L->s[0]) && isfinite(L->s[1]) && isfinite(L->s[2]));
    assert(L->t0 == L->t0 && L->t1 == L->t1 && L->t0 <= L->t1);
    (void)L;
}

/* -------------------------------------------------------- simd_*.c */

/* The portable path of fsp_clip_cyrus_beck_simd, after the sphere test and the bounds. */
int fspi_clip_cb_portable(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                          const fspi_clip_qbounds *q);

#if FSPI_CLIP_X86
/* The AVX2 path, like the portable one. */
int fspi_clip_cb_avx2(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                      const fspi_clip_qbounds *q);
/* The AVX2 path at up to 16 planes (nf8 <= 16): the whole query, the line's checks
 * included. */
int fspi_clip_cb_avx2_small(fsp_clip_result *res, const fsp_clip_poly *P,
                            const fsp_clip_line *L);
/* The AVX-512 path: the whole query, the line's checks included. */
int fspi_clip_cb_avx512(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L);
#endif

/* ---------------------------------------------------------------- walk.c */

/* The walk facet through which the ray from p along s leaves the polyhedron, walked to
 * from walk facet f; -1 when the walk cannot tell (fill_cmap()'s starts). */
int fspi_clip_walk_exit(const fsp_clip_poly *P, const double p[3], const double s[3], int f);

/* fsp_clip_batch's walk: lines[0..n-1], the starts of the lines ahead fetched. */
size_t fspi_clip_walk_batch(fsp_clip_result *res, const fsp_clip_poly *P,
                            const fsp_clip_line *L, size_t n);

/* ---------------------------------------------------------------- batch.c */

/* What the sphere cull of fsp_clip_batch's kernels across lines did (the AVX2 and AVX-512
 * paths; the portable path has no cull and counts nothing): chunks of up to 64 lines
 * seen, chunks the cull ran on, lines it answered as misses. */
typedef struct fspi_clip_batch_stats {
    size_t chunks, culled_chunks, culled_lines;
} fspi_clip_batch_stats;

/* fsp_clip_batch's Cyrus–Beck across lines, adding to *st when it is not NULL (the tests
 * watch the cull with it; fsp_clip_batch passes NULL). */
size_t fspi_clip_batch_across(fsp_clip_result *res, const fsp_clip_poly *P,
                              const fsp_clip_line *L, size_t n, fspi_clip_batch_stats *st);

/* ---------------------------------------------------------------- dual.c */

/* Two unit normals u1, u2 with s, u1, u2 orthogonal: the line is {σ1 = 0} ∩ {σ2 = 0},
 * σi(x) = ui · x - oi. ρ1 = {σ1 = 0} passes through the vertex centroid g (or, for a line
 * passing within 1e-3 R of g, close to it), so it always cuts the polyhedron properly.
 * delta is the margin of decisions on σ values for this line: the polyhedron's plus the
 * rounding of σ, which grows with the distance of p from the polyhedron. */
typedef struct fspi_clip_duals {
    double u1[3], u2[3], o1, o2, delta;
} fspi_clip_duals;

void fspi_clip_make_duals(fspi_clip_duals *D, const fsp_clip_poly *P, const fsp_clip_line *L);

/* Ends a search that found the facets fa, fb containing the line points: orders them by
 * n · s and finishes through their planes. */
int fspi_clip_dual_finish(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                          int fa, int fb);

/* σ of vertex v for the plane (u, o). */
static inline double fspi_clip_sig(const double u[3], double o, const fsp_clip_poly *P, int v)
{
    const fsp_real *x = P->va + 4 * v;
    return u[0] * x[0] + u[1] * x[1] + u[2] * x[2] - o;
}

/* σ2 where edge a-b crosses σ1 = 0 (σ1 of a and b on different sides); symmetric in a, b. */
static inline double fspi_clip_crossing(double s1a, double s2a, double s1b, double s2b)
{
    return (s2a * s1b - s2b * s1a) / (s1b - s1a);
}

#endif
