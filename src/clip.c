/* src/clip.c — convex polyhedra and their line clippers (see include/facespline/clip.h).
 *
 * Every fast method works in double precision and proves its answer with error bounds
 * (`qbounds`); a query too close to call is handed to exact_query(), Cyrus–Beck over
 * floating-point expansions (Shewchuk's two-sum / two-product), so all methods agree
 * with the exact definition of a hit. */
#include <assert.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "facespline/clip.h"
#include "text_int.h"

#if defined(__GNUC__) && defined(__x86_64__) && !defined(FSP_NO_AVX2)
#include <immintrin.h>
#define HAVE_AVX2_PATH 1
#else
#define HAVE_AVX2_PATH 0
#endif

/* |b| = |n · s| below BETA * |s|_1 counts as "near parallel" to a facet plane. */
#define BETA (1.0 / 1048576.0)
#define UNIT (DBL_EPSILON * 0.5)

struct fsp_clip_poly {
    int nv, nf, ni, nf4, cmk;
    fsp_real *nx, *ny, *nz, *nd; /* unit planes, structure of arrays, padded */
    fsp_real *pl;                /* the same planes as nx ny nz d per facet */
    fsp_real *vx, *vy, *vz;      /* vertices */
    int *fstart, *fv;            /* facet loops */
    int *twin;                   /* corner of the opposite half-edge */
    int *cfacet;                 /* facet of each corner */
    int *vcorner;                /* a corner leaving each vertex, -1 when unused */
    int *cmap;                   /* direction map: 6 cmk^2 cells, a vertex in each, the starts
                                  * of the walk */
    fsp_real *va;                /* vertices again as x y z 0, for the walk's locality */
    int *cnext, *cprev;          /* the next and previous corner in the facet loop */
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

/* ---------------------------------------------------------------- workspace layout */

typedef struct layout {
    size_t off_poly, off_soa, off_pl, off_v, off_fstart, off_fv, off_twin, off_cfacet,
        off_vcorner, off_cmap, off_va, off_next, off_prev, off_hash, total;
    int nf4, nsoa, hsize, cmk;
} layout;

static size_t up(size_t x)
{
    return (x + 63u) & ~(size_t)63u;
}

static void make_layout(layout *L, int nv, int nf, int ni)
{
    size_t o = 0;
    int h = 16;
    L->nf4 = (nf + 7) & ~3;
    L->nsoa = (nf + 15) & ~7; /* >= nf4 and a multiple of 8: room for blocks of 4 and 8 */
    while (h < 2 * ni)
        h *= 2;
    L->hsize = h;
    /* The direction map: about two vertices a cell. */
    L->cmk = 1;
    while (12 * L->cmk * L->cmk < nv)
        L->cmk++;
    L->off_poly = o; o = up(o + sizeof(fsp_clip_poly));
    L->off_soa = o; o = up(o + 4 * (size_t)L->nsoa * sizeof(fsp_real));
    L->off_pl = o; o = up(o + 4 * (size_t)nf * sizeof(fsp_real));
    L->off_v = o; o = up(o + 3 * (size_t)nv * sizeof(fsp_real));
    L->off_fstart = o; o = up(o + ((size_t)nf + 1) * sizeof(int));
    L->off_fv = o; o = up(o + (size_t)ni * sizeof(int));
    L->off_twin = o; o = up(o + (size_t)ni * sizeof(int));
    L->off_cfacet = o; o = up(o + (size_t)ni * sizeof(int));
    L->off_vcorner = o; o = up(o + (size_t)nv * sizeof(int));
    L->off_cmap = o; o = up(o + 6 * (size_t)L->cmk * (size_t)L->cmk * sizeof(int));
    L->off_va = o; o = up(o + 4 * (size_t)nv * sizeof(fsp_real));
    L->off_next = o; o = up(o + (size_t)ni * sizeof(int));
    L->off_prev = o; o = up(o + (size_t)ni * sizeof(int));
    L->off_hash = o; o = up(o + (size_t)h * sizeof(int));
    L->total = o + 64; /* room to align the base */
}

size_t fsp_clip_workspace_size(int nvertices, int nfacets, int nindices)
{
    layout L;
    if (nvertices < 0 || nfacets < 0 || nindices < 0 || nvertices > FSP_CLIP_MAX_VERTICES ||
        nfacets > FSP_CLIP_MAX_FACETS || nindices > FSP_CLIP_MAX_INDICES)
        return 0;
    make_layout(&L, nvertices, nfacets, nindices);
    return L.total;
}

size_t fsp_clip_scratch_size(const fsp_clip_poly *poly)
{
    assert(poly);
    return 2 * (size_t)poly->nv * sizeof(fsp_real) + 64;
}

int fsp_clip_facets(const fsp_clip_poly *poly)
{
    assert(poly);
    return poly->nf;
}

int fsp_clip_vertices(const fsp_clip_poly *poly)
{
    assert(poly);
    return poly->nv;
}

void fsp_clip_plane(fsp_real out[4], const fsp_clip_poly *poly, int facet)
{
    assert(poly && out && facet >= 0 && facet < poly->nf);
    memcpy(out, poly->pl + 4 * facet, 4 * sizeof(fsp_real));
}

/* ---------------------------------------------------------------------- building */

static int corner_next(const fsp_clip_poly *P, int c)
{
    return P->cnext[c];
}


static unsigned hash2(int a, int b, int mask)
{
    uint32_t h = (uint32_t)a * 2654435761u ^ ((uint32_t)b * 2246822519u + 0x9e3779b9u);
    h ^= h >> 15;
    return (unsigned)(h & (uint32_t)mask);
}

/* Names the facet in diag->field ("facet 12"), so a tool can point at its line. */
static fsp_result at_facet(int f, fsp_diag *diag, fsp_result r)
{
    if (diag)
        snprintf(diag->field, sizeof diag->field, "facet %d", f);
    return r;
}

/* The walk's direction map: each cell holds a vertex whose direction from the centre c
 * falls in it, or (a cell no vertex falls in) that of the nearest filled cell along its
 * row, else along its column, else of the first vertex. */
static int cmap_cell(const fsp_clip_poly *P, const double d[3]);

static void fill_cmap(fsp_clip_poly *P)
{
    const int k = P->cmk, n = 6 * k * k;
    int v, c, any = -1, face, i, j;
    for (c = 0; c < n; c++)
        P->cmap[c] = -1;
    for (v = 0; v < P->nv; v++) {
        double d[3];
        if (P->vcorner[v] < 0)
            continue;
        d[0] = P->vx[v] - P->c[0];
        d[1] = P->vy[v] - P->c[1];
        d[2] = P->vz[v] - P->c[2];
        c = cmap_cell(P, d);
        if (P->cmap[c] < 0)
            P->cmap[c] = v;
        if (any < 0)
            any = v;
    }
    for (face = 0; face < 6; face++) {
        int *m = P->cmap + face * k * k, pass;
        /* Rows (stride 1 within a row of k), then columns (stride k). */
        for (pass = 0; pass < 2; pass++) {
            const int step = pass ? k : 1, line = pass ? 1 : k;
            for (i = 0; i < k; i++) {
                int *r = m + i * line, last = -1;
                for (j = 0; j < k; j++)
                    if (r[j * step] >= 0)
                        last = r[j * step];
                    else if (last >= 0)
                        r[j * step] = last;
                for (j = k - 1, last = -1; j >= 0; j--)
                    if (r[j * step] >= 0)
                        last = r[j * step];
                    else if (last >= 0)
                        r[j * step] = last;
            }
        }
        for (c = 0; c < k * k; c++)
            if (m[c] < 0)
                m[c] = any;
    }
}

fsp_result fsp_clip_build(fsp_clip_poly **out, const fsp_polyhedron *poly,
                          const fsp_clip_desc *desc, void *work, size_t work_size,
                          fsp_diag *diag)
{
    layout L;
    fsp_clip_poly *P;
    char *base;
    int nv, nf, ni, f, c, v, i, used, hmask;
    fsp_real scale = 0, tol, resid = 0, lo[3], hi[3], cen[3] = { 0, 0, 0 };

    assert(out && poly && work);
    nv = poly->nvertices;
    nf = poly->nfacets;
    assert(nv >= 0 && nf >= 0 && (nv == 0 || poly->vertices));
    assert(nf == 0 || (poly->facet_start && poly->facet_vertices));
    if (desc && (desc->simd < FSP_CLIP_SIMD_AUTO || desc->simd > FSP_CLIP_SIMD_AVX512))
        return fsp_diag_fail(diag, FSP_E_RANGE, 0, "simd", "simd path %d is not one of 0..3",
                             (int)desc->simd);
    if (nv > FSP_CLIP_MAX_VERTICES || nf > FSP_CLIP_MAX_FACETS)
        return fsp_diag_fail(diag, FSP_E_TOO_LARGE, 0, "polyhedron",
                             "%d vertices and %d facets exceed the limits", nv, nf);
    if (nv < 4 || nf < 4)
        return fsp_diag_fail(diag, FSP_E_NOT_CLOSED, 0, "polyhedron",
                             "%d vertices and %d facets cannot close a solid", nv, nf);
    if (poly->facet_start[0] != 0)
        return fsp_diag_fail(diag, FSP_E_RANGE, 0, "facet 0", "facet_start[0] is %d, not 0",
                             poly->facet_start[0]);
    for (f = 0; f < nf; f++) {
        int k = poly->facet_start[f + 1] - poly->facet_start[f];
        if (k < 3 || poly->facet_start[f + 1] > FSP_CLIP_MAX_INDICES)
            return at_facet(f, diag,
                            fsp_diag_fail(diag, k < 3 ? FSP_E_RANGE : FSP_E_TOO_LARGE, 0, "facet",
                                 "facet %d has %d vertices", f, k));
    }
    ni = poly->facet_start[nf];
    make_layout(&L, nv, nf, ni);
    if (work_size < L.total)
        return fsp_diag_fail(diag, FSP_E_BUFFER, 0, "workspace", "%zu bytes given, %zu needed",
                             work_size, L.total);
    for (i = 0; i < ni; i++)
        if (poly->facet_vertices[i] < 0 || poly->facet_vertices[i] >= nv)
            return fsp_diag_fail(diag, FSP_E_RANGE, 0, "facet",
                                 "index %d is vertex %d, outside 0..%d", i,
                                 poly->facet_vertices[i], nv - 1);
    for (i = 0; i < 3 * nv; i++) {
        if (!isfinite(poly->vertices[i]))
            return fsp_diag_fail(diag, FSP_E_NOT_FINITE, 0, "vertex",
                                 "vertex %d has a coordinate that is not finite", i / 3);
        if (fabs(poly->vertices[i]) > scale)
            scale = fabs(poly->vertices[i]);
    }
    if (poly->planes)
        for (i = 0; i < 4 * nf; i++)
            if (!isfinite(poly->planes[i]))
                return fsp_diag_fail(diag, FSP_E_NOT_FINITE, 0, "plane",
                                     "plane %d is not finite", i / 4);
    if (!(scale > 0))
        return fsp_diag_fail(diag, FSP_E_DEGENERATE, 0, "polyhedron", "all vertices are 0");
    tol = desc && desc->tolerance > 0 ? desc->tolerance : 1e-9 * scale;

    base = (char *)work;
    base += (64u - ((uintptr_t)base & 63u)) & 63u;
    P = (fsp_clip_poly *)(void *)(base + L.off_poly);
    memset(P, 0, sizeof *P);
    P->nv = nv;
    P->nf = nf;
    P->ni = ni;
    P->nf4 = L.nf4;
    P->nx = (fsp_real *)(void *)(base + L.off_soa);
    P->ny = P->nx + L.nsoa;
    P->nz = P->ny + L.nsoa;
    P->nd = P->nz + L.nsoa;
    P->pl = (fsp_real *)(void *)(base + L.off_pl);
    P->vx = (fsp_real *)(void *)(base + L.off_v);
    P->vy = P->vx + nv;
    P->vz = P->vy + nv;
    P->fstart = (int *)(void *)(base + L.off_fstart);
    P->fv = (int *)(void *)(base + L.off_fv);
    P->twin = (int *)(void *)(base + L.off_twin);
    P->cfacet = (int *)(void *)(base + L.off_cfacet);
    P->vcorner = (int *)(void *)(base + L.off_vcorner);
    P->cmap = (int *)(void *)(base + L.off_cmap);
    P->cmk = L.cmk;
    P->va = (fsp_real *)(void *)(base + L.off_va);
    P->cnext = (int *)(void *)(base + L.off_next);
    P->cprev = (int *)(void *)(base + L.off_prev);
    {
        int *hash = (int *)(void *)(base + L.off_hash);
        hmask = L.hsize - 1;
        for (i = 0; i < L.hsize; i++)
            hash[i] = -1;
        for (v = 0; v < nv; v++) {
            P->vx[v] = poly->vertices[3 * v];
            P->vy[v] = poly->vertices[3 * v + 1];
            P->vz[v] = poly->vertices[3 * v + 2];
            memcpy(P->va + 4 * v, poly->vertices + 3 * v, 3 * sizeof(fsp_real));
            P->va[4 * v + 3] = 0;
            P->vcorner[v] = -1;
        }
        memcpy(P->fstart, poly->facet_start, ((size_t)nf + 1) * sizeof(int));
        memcpy(P->fv, poly->facet_vertices, (size_t)ni * sizeof(int));
        for (f = 0; f < nf; f++)
            for (c = P->fstart[f]; c < P->fstart[f + 1]; c++) {
                P->cfacet[c] = f;
                P->cnext[c] = c + 1 == P->fstart[f + 1] ? P->fstart[f] : c + 1;
                P->cprev[c] = c == P->fstart[f] ? P->fstart[f + 1] - 1 : c - 1;
            }
        /* Half-edges: each directed edge once, each with its opposite. */
        for (c = 0; c < ni; c++) {
            int a = P->fv[c], b = P->fv[corner_next(P, c)];
            unsigned h = hash2(a, b, hmask);
            if (a == b)
                return at_facet(P->cfacet[c], diag,
                                fsp_diag_fail(diag, FSP_E_DEGENERATE, 0, "facet",
                                     "facet %d repeats vertex %d", P->cfacet[c], a));
            while (hash[h] >= 0) {
                int e = hash[h];
                if (P->fv[e] == a && P->fv[corner_next(P, e)] == b)
                    return at_facet(P->cfacet[c], diag,
                                    fsp_diag_fail(diag, FSP_E_ORIENTATION, 0, "facet",
                                         "facets %d and %d both run edge %d-%d the same way "
                                         "(inconsistent winding)",
                                         P->cfacet[e], P->cfacet[c], a, b));
                h = (h + 1) & (unsigned)hmask;
            }
            hash[h] = c;
            if (P->vcorner[a] < 0)
                P->vcorner[a] = c;
        }
        for (c = 0; c < ni; c++) {
            int a = P->fv[c], b = P->fv[corner_next(P, c)];
            unsigned h = hash2(b, a, hmask);
            P->twin[c] = -1;
            while (hash[h] >= 0) {
                int e = hash[h];
                if (P->fv[e] == b && P->fv[corner_next(P, e)] == a) {
                    P->twin[c] = e;
                    break;
                }
                h = (h + 1) & (unsigned)hmask;
            }
            if (P->twin[c] < 0)
                return at_facet(P->cfacet[c], diag,
                                fsp_diag_fail(diag, FSP_E_NOT_CLOSED, 0, "facet",
                                     "edge %d-%d of facet %d has no opposite facet", a, b,
                                     P->cfacet[c]));
        }
    }
    used = 0;
    for (v = 0; v < nv; v++)
        if (P->vcorner[v] >= 0) {
            if (!used) {
                lo[0] = hi[0] = P->vx[v];
                lo[1] = hi[1] = P->vy[v];
                lo[2] = hi[2] = P->vz[v];
            }
            lo[0] = fmin(lo[0], P->vx[v]); hi[0] = fmax(hi[0], P->vx[v]);
            lo[1] = fmin(lo[1], P->vy[v]); hi[1] = fmax(hi[1], P->vy[v]);
            lo[2] = fmin(lo[2], P->vz[v]); hi[2] = fmax(hi[2], P->vz[v]);
            cen[0] += P->vx[v];
            cen[1] += P->vy[v];
            cen[2] += P->vz[v];
            used++;
        }
    if (used - ni / 2 + nf != 2)
        return fsp_diag_fail(diag, FSP_E_NOT_CLOSED, 0, "polyhedron",
                             "V - E + F = %d - %d + %d is not 2: not one closed sphere", used,
                             ni / 2, nf);
    for (i = 0; i < 3; i++)
        P->g[i] = cen[i] /= used;
    /* Planes: unit normals, outward, consistent with the loops. */
    for (f = 0; f < nf; f++) {
        fsp_real nw[3] = { 0, 0, 0 }, g[3] = { 0, 0, 0 }, n[3], d, len;
        int k0 = P->fstart[f], k1 = P->fstart[f + 1];
        for (c = k0; c < k1; c++) {
            int a = P->fv[c], b = P->fv[corner_next(P, c)];
            nw[0] += (P->vy[a] - P->vy[b]) * (P->vz[a] + P->vz[b]);
            nw[1] += (P->vz[a] - P->vz[b]) * (P->vx[a] + P->vx[b]);
            nw[2] += (P->vx[a] - P->vx[b]) * (P->vy[a] + P->vy[b]);
            g[0] += P->vx[a];
            g[1] += P->vy[a];
            g[2] += P->vz[a];
        }
        len = sqrt(nw[0] * nw[0] + nw[1] * nw[1] + nw[2] * nw[2]);
        if (!(len > 1e-300) || len < 1e-14 * scale * scale)
            return at_facet(f, diag,
                            fsp_diag_fail(diag, FSP_E_DEGENERATE, 0, "facet",
                                          "facet %d has zero area", f));
        if (poly->planes) {
            const fsp_real *q = poly->planes + 4 * f;
            fsp_real ql = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
            if (!(ql > 0))
                return at_facet(f, diag, fsp_diag_fail(diag, FSP_E_DEGENERATE, 0, "plane",
                                     "plane %d has a zero normal", f));
            n[0] = q[0] / ql;
            n[1] = q[1] / ql;
            n[2] = q[2] / ql;
            d = q[3] / ql;
            if (n[0] * nw[0] + n[1] * nw[1] + n[2] * nw[2] <= 0)
                return at_facet(f, diag, fsp_diag_fail(diag, FSP_E_ORIENTATION, 0, "plane",
                                     "plane %d points against the winding of its facet", f));
        } else {
            n[0] = nw[0] / len;
            n[1] = nw[1] / len;
            n[2] = nw[2] / len;
            d = (n[0] * g[0] + n[1] * g[1] + n[2] * g[2]) / (k1 - k0);
        }
        P->nx[f] = P->pl[4 * f] = n[0];
        P->ny[f] = P->pl[4 * f + 1] = n[1];
        P->nz[f] = P->pl[4 * f + 2] = n[2];
        P->nd[f] = P->pl[4 * f + 3] = d;
        for (c = k0; c < k1; c++) {
            int a = P->fv[c];
            fsp_real r = fabs(n[0] * P->vx[a] + n[1] * P->vy[a] + n[2] * P->vz[a] - d);
            if (!(r <= tol))
                return at_facet(f, diag, fsp_diag_fail(diag, FSP_E_DEGENERATE, 0, "facet",
                                     "vertex %d lies %.3g off the plane of facet %d", a, r, f));
            if (r > resid)
                resid = r;
        }
        {
            fsp_real m = n[0] * cen[0] + n[1] * cen[1] + n[2] * cen[2] - d;
            if (m >= tol)
                return at_facet(f, diag, fsp_diag_fail(diag, FSP_E_ORIENTATION, 0, "plane",
                                     "plane %d points inward (the centroid is outside it)", f));
            if (!(m < -tol))
                return at_facet(f, diag, fsp_diag_fail(diag, FSP_E_DEGENERATE, 0, "plane",
                                     "the polyhedron is flat at plane %d", f));
        }
        if (fabs(d) > P->dmax)
            P->dmax = fabs(d);
    }
    for (f = nf; f < L.nsoa; f++) { /* padding planes that never constrain */
        P->nx[f] = P->ny[f] = P->nz[f] = 0;
        P->nd[f] = 1e300;
    }
    /* Local convexity: across every edge, the neighbour's vertices are inside. */
    for (c = 0; c < ni; c++) {
        int fa = P->cfacet[c], fb = P->cfacet[P->twin[c]], k;
        const fsp_real *q = P->pl + 4 * fa;
        for (k = P->fstart[fb]; k < P->fstart[fb + 1]; k++) {
            int a = P->fv[k];
            fsp_real r = q[0] * P->vx[a] + q[1] * P->vy[a] + q[2] * P->vz[a] - q[3];
            if (!(r <= tol))
                return at_facet(fa, diag, fsp_diag_fail(diag, FSP_E_NOT_CONVEX, 0, "facet",
                                     "vertex %d of facet %d lies %.3g outside facet %d", a, fb,
                                     r, fa));
            if (r > resid)
                resid = r;
        }
    }
    P->radius = 0;
    for (i = 0; i < 3; i++)
        P->c[i] = 0.5 * (lo[i] + hi[i]);
    for (v = 0; v < nv; v++) {
        fsp_real dx, dy, dz, r1;
        if (P->vcorner[v] < 0)
            continue;
        dx = P->vx[v] - P->c[0];
        dy = P->vy[v] - P->c[1];
        dz = P->vz[v] - P->c[2];
        P->radius = fmax(P->radius, sqrt(dx * dx + dy * dy + dz * dz));
        r1 = fabs(P->vx[v]) + fabs(P->vy[v]) + fabs(P->vz[v]);
        P->vmax1 = fmax(P->vmax1, r1);
    }
    fill_cmap(P);
    P->delta = fmax(1e-9 * scale, 1e3 * resid);
    P->radius = P->radius * (1 + 1e-6) + 4 * P->delta;
    for (i = 0; i < 3; i++) {
        P->blo[i] = lo[i] - 1e-6 * (hi[i] - lo[i]) - 4 * P->delta;
        P->bhi[i] = hi[i] + 1e-6 * (hi[i] - lo[i]) + 4 * P->delta;
    }
    P->vmax1 = P->vmax1 * (1 + 1e-6) + P->delta;
    /* make_bounds()'s thresholds as linear functions of |p|_1, for the AVX-512 path: with
     * ea = 8u (dmax + |p|_1), eb = 8u |s|_1, T = sqrt(3) (|p|_1 + vmax1) / |s|_1,
     *   ath = 2 T BETA |s|_1 + 2 ea
     *       = 2 sqrt(3) BETA (vmax1 + |p|_1) + 16u (dmax + |p|_1),
     *   gap |s|_1 = (8 / BETA) (ea + 2 T eb) + 16u T |s|_1
     *       = (64u / BETA) (dmax + |p|_1) + sqrt(3) (128u / BETA + 16u) (vmax1 + |p|_1),
     * each raised by 1e-9 against the rounding of both forms. */
    {
        const double r3 = 1.7320508075688773, k = 1 + 1e-9;
        const double g = r3 * (128 * UNIT / BETA + 16 * UNIT);
        P->ath0 = k * (2 * r3 * BETA * P->vmax1 + 16 * UNIT * P->dmax);
        P->ath1 = k * (2 * r3 * BETA + 16 * UNIT);
        P->gap0 = k * (64 * UNIT / BETA * P->dmax + g * P->vmax1);
        P->gap1 = k * (64 * UNIT / BETA + g);
    }
    P->nf8 = (nf + 7) & ~7;
    {
        const fsp_clip_simd want = desc && desc->simd != FSP_CLIP_SIMD_AUTO ? desc->simd
                                                                            : FSP_CLIP_SIMD_AVX512;
        P->avx2 = want >= FSP_CLIP_SIMD_AVX2 && fsp_clip_simd_avx2();
        P->avx512 = want >= FSP_CLIP_SIMD_AVX512 && fsp_clip_simd_avx512();
    }
    *out = P;
    return FSP_OK;
}

/* ------------------------------------------------------------ exact arithmetic */

/* Nonoverlapping expansions in increasing magnitude, zero components removed. */
#define EXP_MAX 200

static void two_sum(double a, double b, double *x, double *y)
{
    double s = a + b, bv = s - a, av = s - bv;
    *x = s;
    *y = (a - av) + (b - bv);
}

static int exp_grow(const double *e, int n, double b, double *h)
{
    double q = b, hh;
    int i, k = 0;
    for (i = 0; i < n; i++) {
        two_sum(q, e[i], &q, &hh);
        if (hh != 0)
            h[k++] = hh;
    }
    if (q != 0 || k == 0)
        h[k++] = q;
    return k;
}

static int exp_add(const double *e, int n, const double *f, int m, double *h)
{
    double tmp[EXP_MAX];
    int i, k = n;
    assert(n + m <= EXP_MAX);
    memcpy(h, e, (size_t)n * sizeof *h);
    for (i = 0; i < m; i++) {
        k = exp_grow(h, k, f[i], tmp);
        memcpy(h, tmp, (size_t)k * sizeof *h);
    }
    return k;
}

static int exp_scale(const double *e, int n, double b, double *h)
{
    double q, hh, p1, p0, s;
    int i, k = 0;
    q = e[0] * b;
    hh = fma(e[0], b, -q);
    if (hh != 0)
        h[k++] = hh;
    for (i = 1; i < n; i++) {
        p1 = e[i] * b;
        p0 = fma(e[i], b, -p1);
        two_sum(q, p0, &s, &hh);
        if (hh != 0)
            h[k++] = hh;
        two_sum(p1, s, &q, &hh);
        if (hh != 0)
            h[k++] = hh;
    }
    if (q != 0 || k == 0)
        h[k++] = q;
    return k;
}

static int exp_mul(const double *e, int n, const double *f, int m, double *h)
{
    double part[2 * 8 + 2], acc[EXP_MAX];
    int i, k = 0, np;
    assert(n <= 8);
    h[0] = 0;
    k = 1;
    for (i = 0; i < m; i++) {
        np = exp_scale(e, n, f[i], part);
        k = exp_add(h, k, part, np, acc);
        memcpy(h, acc, (size_t)k * sizeof *h);
    }
    return k;
}

static int exp_sign(const double *e, int n)
{
    return e[n - 1] > 0 ? 1 : e[n - 1] < 0 ? -1 : 0;
}

static double exp_approx(const double *e, int n)
{
    double s = 0;
    int i;
    for (i = 0; i < n; i++)
        s += e[i];
    return s;
}

/* a = d - n·p and b = n·s of plane j, exactly. */
typedef struct xab {
    double a[8], b[8];
    int na, nb;
} xab;

static void exact_ab(xab *x, const fsp_clip_poly *P, int j, const fsp_clip_line *L)
{
    const fsp_real *q = P->pl + 4 * j;
    double h[8];
    int i;
    x->a[0] = q[3];
    x->na = 1;
    x->nb = 1;
    x->b[0] = 0;
    for (i = 0; i < 3; i++) {
        double pr = -q[i] * L->p[i], pe = fma(-q[i], L->p[i], -pr);
        x->na = exp_grow(x->a, x->na, pe, h);
        memcpy(x->a, h, (size_t)x->na * sizeof *h);
        x->na = exp_grow(x->a, x->na, pr, h);
        memcpy(x->a, h, (size_t)x->na * sizeof *h);
        pr = q[i] * L->s[i];
        pe = fma(q[i], L->s[i], -pr);
        x->nb = exp_grow(x->b, x->nb, pe, h);
        memcpy(x->b, h, (size_t)x->nb * sizeof *h);
        x->nb = exp_grow(x->b, x->nb, pr, h);
        memcpy(x->b, h, (size_t)x->nb * sizeof *h);
    }
}

/* sign(a_j / b_j - a_k / b_k), both b nonzero. */
static int exact_cmp(const xab *j, const xab *k)
{
    double p1[EXP_MAX], p2[EXP_MAX], r[EXP_MAX];
    int n1 = exp_mul(j->a, j->na, k->b, k->nb, p1), n2, nr, i;
    n2 = exp_mul(k->a, k->na, j->b, j->nb, p2);
    for (i = 0; i < n2; i++)
        p2[i] = -p2[i];
    nr = exp_add(p1, n1, p2, n2, r);
    return exp_sign(r, nr) * exp_sign(j->b, j->nb) * exp_sign(k->b, k->nb);
}

/* sign(a_j / b_j - t), b nonzero, t finite. */
static int exact_vs(const xab *j, double t)
{
    double p[20], r[EXP_MAX];
    int np = exp_scale(j->b, j->nb, -t, p), nr;
    nr = exp_add(j->a, j->na, p, np, r);
    return exp_sign(r, nr) * exp_sign(j->b, j->nb);
}

static double xab_t(const xab *x)
{
    return exp_approx(x->a, x->na) / exp_approx(x->b, x->nb);
}

static int miss(fsp_clip_result *res)
{
    res->hit = 0;
    res->t_in = res->t_out = 0;
    res->facet_in = res->facet_out = -1;
    return 0;
}

/* Cyrus–Beck with exact decisions. Each plane is first judged in double with an error
 * bound; only signs and comparisons too close for the bound are settled with expansions,
 * and the final decisions (entry against exit, t0 and t1) always are. */
static int exact_query(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    xab cur, ent, ext;
    int j, je = -1, jx = -1, szero = L->s[0] == 0 && L->s[1] == 0 && L->s[2] == 0;
    int lo_is_t0, hi_is_t1;
    double t_lo, t_hi, te = 0, tx = 0, ee = 0, ex = 0;
    double s1 = fabs(L->s[0]) + fabs(L->s[1]) + fabs(L->s[2]);
    double p1 = fabs(L->p[0]) + fabs(L->p[1]) + fabs(L->p[2]);
    double ea = 8 * UNIT * (P->dmax + p1), eb = 8 * UNIT * s1;
    for (j = 0; j < P->nf; j++) {
        const fsp_real *n = P->pl + 4 * j;
        double a = n[3] - (n[0] * L->p[0] + n[1] * L->p[1] + n[2] * L->p[2]);
        double b = n[0] * L->s[0] + n[1] * L->s[1] + n[2] * L->s[2], t, et;
        int sb, have = 0, take;
        if (b > eb)
            sb = 1;
        else if (b < -eb)
            sb = -1;
        else {
            exact_ab(&cur, P, j, L);
            have = 1;
            sb = exp_sign(cur.b, cur.nb);
        }
        if (sb == 0) {
            if (a < -ea)
                return miss(res);
            if (a > ea)
                continue;
            if (exp_sign(cur.a, cur.na) < 0)
                return miss(res);
            continue;
        }
        t = a / b;
        et = fabs(b) > 2 * eb ? 2 * (ea + fabs(t) * eb) / fabs(b) + 2 * UNIT * fabs(t) : INFINITY;
        if (sb < 0) {
            if (je < 0 || t - et > te + ee)
                take = 1;
            else if (t + et < te - ee)
                take = 0;
            else {
                if (!have)
                    exact_ab(&cur, P, j, L);
                have = 1;
                take = exact_cmp(&cur, &ent) > 0;
            }
            if (take) {
                if (!have)
                    exact_ab(&cur, P, j, L);
                ent = cur;
                je = j;
                te = t;
                ee = et;
            }
        } else {
            if (jx < 0 || t + et < tx - ex)
                take = 1;
            else if (t - et > tx + ex)
                take = 0;
            else {
                if (!have)
                    exact_ab(&cur, P, j, L);
                have = 1;
                take = exact_cmp(&cur, &ext) < 0;
            }
            if (take) {
                if (!have)
                    exact_ab(&cur, P, j, L);
                ext = cur;
                jx = j;
                tx = t;
                ex = et;
            }
        }
    }
    if (szero) {
        res->hit = 1;
        res->t_in = L->t0;
        res->t_out = L->t1;
        res->facet_in = res->facet_out = -1;
        return 1;
    }
    assert(je >= 0 && jx >= 0); /* a bounded polyhedron is entered and left */
    /* lo = max(t_e, t0), hi = min(t_x, t1); hit iff lo <= hi. */
    lo_is_t0 = isfinite(L->t0) && exact_vs(&ent, L->t0) <= 0;
    hi_is_t1 = isfinite(L->t1) && exact_vs(&ext, L->t1) >= 0;
    if (lo_is_t0 && hi_is_t1) {
        if (L->t0 > L->t1)
            return miss(res);
    } else if (lo_is_t0) {
        if (exact_vs(&ext, L->t0) < 0)
            return miss(res);
    } else if (hi_is_t1) {
        if (exact_vs(&ent, L->t1) > 0)
            return miss(res);
    } else if (exact_cmp(&ent, &ext) > 0) {
        return miss(res);
    }
    t_lo = lo_is_t0 ? L->t0 : xab_t(&ent);
    t_hi = hi_is_t1 ? L->t1 : xab_t(&ext);
    if (t_hi < t_lo) /* a single point whose two roundings crossed */
        t_hi = t_lo;
    res->hit = 1;
    res->t_in = t_lo;
    res->t_out = t_hi;
    res->facet_in = lo_is_t0 ? -1 : je;
    res->facet_out = hi_is_t1 ? -1 : jx;
    return 1;
}

int fsp_clip_exact(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    assert(res && P && L && !(L->t0 > L->t1) && L->t0 == L->t0 && L->t1 == L->t1);
    return exact_query(res, P, L);
}

/* --------------------------------------------------------- floating-point bounds */

typedef struct qbounds {
    double bth;  /* |b| below this: near parallel */
    double ath;  /* ... and |a| below this too: the plane may decide, hand to exact */
    double gap;  /* an interval shorter than this (or a miss by less) is too close */
} qbounds;

static void make_bounds(qbounds *q, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    double s1 = fabs(L->s[0]) + fabs(L->s[1]) + fabs(L->s[2]);
    double p1 = fabs(L->p[0]) + fabs(L->p[1]) + fabs(L->p[2]);
    double inv = 1.0 / s1;
    double T = (p1 + P->vmax1) * 1.7320508075688773 * inv; /* |t| in the polyhedron */
    double ea = 8 * UNIT * (P->dmax + p1), eb = 8 * UNIT * s1;
    q->bth = BETA * s1;
    q->ath = 2 * T * q->bth + 2 * ea;
    /* A plane with |b| >= bth meeting the line at |t| <= 2T has t wrong by at most
     * 2 (ea + 2T eb) / bth + 4 u T; the decision needs four times that. */
    q->gap = 4 * (2 * (ea + 2 * T * eb) * inv / BETA + 4 * UNIT * T) + 64 * DBL_MIN;
}

static int is_point(const fsp_clip_line *L)
{
    return L->s[0] == 0 && L->s[1] == 0 && L->s[2] == 0;
}

static void check_line(const fsp_clip_line *L)
{
    assert(L && isfinite(L->p[0]) && isfinite(L->p[1]) && isfinite(L->p[2]));
    assert(isfinite(L->s[0]) && isfinite(L->s[1]) && isfinite(L->s[2]));
    assert(L->t0 == L->t0 && L->t1 == L->t1 && L->t0 <= L->t1);
    (void)L;
}

/* The common end of every method: the entry plane je at te and the exit plane jx at tx
 * (from double arithmetic), clamped to [t0, t1]; certified or handed to exact. */
/* The parameter t of plane j is accurate to 1e-12 (else the exact path recomputes it). */
static int accurate(const fsp_clip_poly *P, const fsp_clip_line *L, int j, double t)
{
    const fsp_real *n = P->pl + 4 * j;
    double s1 = fabs(L->s[0]) + fabs(L->s[1]) + fabs(L->s[2]);
    double p1 = fabs(L->p[0]) + fabs(L->p[1]) + fabs(L->p[2]);
    double b = fabs(n[0] * L->s[0] + n[1] * L->s[1] + n[2] * L->s[2]), at = fabs(t);
    return 2 * (8 * UNIT * (P->dmax + p1) + at * 8 * UNIT * s1) + 2 * UNIT * at * b <=
           1e-12 * fmax(1.0, at) * b;
}

static int finish(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                  const qbounds *q, double te, int je, double tx, int jx)
{
    double lo = te, hi = tx;
    int flo = je, fhi = jx;
    if (L->t0 >= te) {
        lo = L->t0;
        flo = -1;
    }
    if (L->t1 <= tx) {
        hi = L->t1;
        fhi = -1;
    }
    if (!isfinite(te) || !isfinite(tx))
        return exact_query(res, P, L);
    if (hi - lo > q->gap) {
        /* A hit: its parameters must be accurate too (a grazing entry is not). */
        if ((flo >= 0 && !accurate(P, L, flo, lo)) || (fhi >= 0 && !accurate(P, L, fhi, hi)))
            return exact_query(res, P, L);
        res->hit = 1;
        res->t_in = lo;
        res->t_out = hi;
        res->facet_in = flo;
        res->facet_out = fhi;
        return 1;
    }
    if (lo - hi > q->gap)
        return miss(res);
    return exact_query(res, P, L);
}

/* Certified miss when the query stays outside the bounding sphere. */
static int outside_sphere(const fsp_clip_poly *P, const fsp_clip_line *L)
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
        return ww * ss - ws * ws > r2 * ss + 16 * UNIT * ww * ss;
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
        return d2 > r2 * (1 + 1e-6) + 16 * UNIT * (ww + tc * tc * ss);
    }
}

/* Certified miss when the query stays outside the bounding box: the slab test, with the
 * box widened (at build, and by 1e-9 |p|_1 here) far beyond the rounding of the test. */
static int outside_box(const fsp_clip_poly *P, const fsp_clip_line *L)
{
    double lo = L->t0, hi = L->t1, m = 1e-9 * (fabs(L->p[0]) + fabs(L->p[1]) + fabs(L->p[2]));
    int i;
    for (i = 0; i < 3; i++) {
        double a = P->blo[i] - m - L->p[i], b = P->bhi[i] + m - L->p[i], s = L->s[i], ta, tb;
        if (s == 0) {
            if (a > 0 || b < 0)
                return 1;
            continue;
        }
        ta = (s > 0 ? a : b) / s;
        tb = (s > 0 ? b : a) / s;
        lo = ta > lo ? ta : lo;
        hi = tb < hi ? tb : hi;
    }
    return lo > hi;
}

/* ------------------------------------------------------ 1. Cyrus–Beck, textbook */

int fsp_clip_cyrus_beck(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    qbounds q;
    double te = -INFINITY, tx = INFINITY;
    int j, je = -1, jx = -1;
    assert(res && P);
    check_line(L);
    if (is_point(L))
        return exact_query(res, P, L);
    make_bounds(&q, P, L);
    for (j = 0; j < P->nf; j++) {
        const fsp_real *n = P->pl + 4 * j;
        double a = n[3] - (n[0] * L->p[0] + n[1] * L->p[1] + n[2] * L->p[2]);
        double b = n[0] * L->s[0] + n[1] * L->s[1] + n[2] * L->s[2];
        if (fabs(b) < q.bth && fabs(a) < q.ath)
            return exact_query(res, P, L);
        if (b < 0) {
            double t = a / b;
            if (t > te) {
                te = t;
                je = j;
            }
        } else if (b > 0) {
            double t = a / b;
            if (t < tx) {
                tx = t;
                jx = j;
            }
        } else if (a < 0) {
            return miss(res);
        }
    }
    return finish(res, P, L, &q, te, je, tx, jx);
}

/* ------------------------------------- 2. Cyrus–Beck, structure of arrays, early exit */

/* The AVX2 path and the plain-C portable path keep, per lane, the best entry a/b and exit
 * a/b as fractions (no division in the loop): a/b > ae/be with b, be < 0 is a·be > ae·b,
 * and a/b < ax/bx with b, bx > 0 is a·bx < ax·b. Lanes start at 1/-0 = -inf and
 * 1/+0 = +inf. */

#if defined(__GNUC__) && !defined(FSP_NO_VECTOR_EXT)
/* The portable path in GCC/Clang vector extensions, two lanes a vector (SSE2, NEON), eight
 * planes a step. The plain C below (kept for other compilers, and built with
 * -DFSP_NO_VECTOR_EXT) is slower than the textbook loop: gcc does not vectorise it, and it
 * branches. Here, as in the AVX-512 path, each plane's t = a/b is divided out and the sign
 * bit of b (not b < 0: b may be -0) makes it an entry or an exit; a NaN t (a = b = 0, a
 * plane too close to call) loses every comparison. Each lane keeps its best entry and exit
 * and their planes with masks: the only branch is the step's early exit. The rare steps
 * with a plane near parallel to the line are looked at again, for a plane too close to
 * call or one parallel with p outside. No select is on an and/or of two comparisons: gcc
 * 12 has no SSE2 expansion of those and goes one lane at a time. */
typedef double v2d __attribute__((vector_size(16)));
typedef long long v2l __attribute__((vector_size(16)));
typedef double v2d_alias __attribute__((vector_size(16), may_alias)); /* to load doubles */

/* The two lanes' best entry te and exit tx and their planes (-1: none); idx: the planes
 * of the next two. */
typedef struct v2_lanes {
    v2d te, tx;
    v2l je, jx, idx;
} v2_lanes;

/* The line (p, s) and the bounds bth, ath in both lanes. */
typedef struct v2_line {
    v2d px, py, pz, sx, sy, sz, bth, ath;
} v2_line;

static inline v2d v2_abs(v2d x)
{
    const v2l magnitude = { INT64_MAX, INT64_MAX };
    return (v2d)((v2l)x & magnitude);
}

/* m ? x : y in each lane, m all ones or all zeros there. */
static inline v2d v2_sel(v2l m, v2d x, v2d y)
{
    return (v2d)((((v2l)x ^ (v2l)y) & m) ^ (v2l)y);
}

static inline v2l v2_seli(v2l m, v2l x, v2l y)
{
    return ((x ^ y) & m) ^ y;
}

/* a = d - n . p and b = n . s of planes j, j + 1 (j even: the loads are 16-byte aligned). */
static inline void v2_ab(v2d *a, v2d *b, const fsp_clip_poly *P, const v2_line *C, int j)
{
    const v2d nx = *(const v2d_alias *)(P->nx + j), ny = *(const v2d_alias *)(P->ny + j);
    const v2d nz = *(const v2d_alias *)(P->nz + j), nd = *(const v2d_alias *)(P->nd + j);
    *a = nd - (nx * C->px + ny * C->py + nz * C->pz);
    *b = nx * C->sx + ny * C->sy + nz * C->sz;
}

/* Planes j, j + 1 into the lanes of S. Returns the lanes where the plane is near parallel
 * to the line, |b| <= bth: those too close to call and those parallel to it are among them
 * (and the padding planes, b = 0). */
__attribute__((always_inline)) static inline v2l v2_planes(v2_lanes *S, const fsp_clip_poly *P,
                                                           const v2_line *C, int j)
{
    const v2l two = { 2, 2 };
    v2d a, b, t;
    v2l neg, ge, lx;
    v2_ab(&a, &b, P, C, j);
    t = a / b;
    neg = (v2l)b >> 63; /* all ones where the sign bit of b is set */
    ge = (v2l)(t > S->te) & neg;
    lx = (v2l)(t < S->tx) & ~neg;
    S->te = v2_sel(ge, t, S->te);
    S->je = v2_seli(ge, S->idx, S->je);
    S->tx = v2_sel(lx, t, S->tx);
    S->jx = v2_seli(lx, S->idx, S->jx);
    S->idx += two;
    return (v2l)(v2_abs(b) <= C->bth);
}

/* The eight planes from j (padding included), when one is near parallel: -1 when one is
 * too close to call (|b| < bth and |a| < ath), else 1 when one is parallel to the line with
 * p outside it (b == 0 and a < 0), else 0. */
static int v2_parallel(const fsp_clip_poly *P, const v2_line *C, int j)
{
    const v2d zero = { 0, 0 }, pinf = { INFINITY, INFINITY };
    v2l bad = { 0, 0 }, par = { 0, 0 };
    int k;
    for (k = j; k < j + 8; k += 2) {
        v2d a, b;
        v2_ab(&a, &b, P, C, k);
        bad |= (v2l)(v2_sel((v2l)(v2_abs(b) < C->bth), v2_abs(a), pinf) < C->ath);
        par |= (v2l)(v2_sel((v2l)(b == zero), a, zero) < zero);
    }
    return (bad[0] | bad[1]) != 0 ? -1 : (par[0] | par[1]) != 0;
}

static int cb_portable(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                       const qbounds *q)
{
    const v2_line C = { { L->p[0], L->p[0] }, { L->p[1], L->p[1] }, { L->p[2], L->p[2] },
                        { L->s[0], L->s[0] }, { L->s[1], L->s[1] }, { L->s[2], L->s[2] },
                        { q->bth, q->bth },   { q->ath, q->ath } };
    const v2d gap = { q->gap, q->gap };
    const v2d t0g = { L->t0 - q->gap, L->t0 - q->gap }, t1g = { L->t1 + q->gap, L->t1 + q->gap };
    v2_lanes S = { { -INFINITY, -INFINITY }, { INFINITY, INFINITY }, { -1, -1 }, { -1, -1 },
                   { 0, 1 } };
    int j, ke, kx;
    /* Eight planes a step, the last one four when no more are left; past nf the layout
     * has padding planes that never decide, to a multiple of 8 (P->nf8) at least. */
    for (j = 0; j < P->nf; j += 8) {
        v2l near = v2_planes(&S, P, &C, j) | v2_planes(&S, P, &C, j + 2), stop, end;
        if (j + 4 < P->nf)
            near |= v2_planes(&S, P, &C, j + 4) | v2_planes(&S, P, &C, j + 6);
        /* Early exit: in a lane the entry passed the exit, or left [t0, t1]. */
        stop = (v2l)(S.te - S.tx > gap) | (v2l)(S.te > t1g) | (v2l)(S.tx < t0g);
        end = near | stop;
        if ((end[0] | end[1]) != 0) {
            const int par = (near[0] | near[1]) != 0 ? v2_parallel(P, &C, j) : 0;
            if (par < 0)
                return exact_query(res, P, L);
            if (par > 0 || (stop[0] | stop[1]) != 0)
                return miss(res);
        }
    }
    /* The better lane, without a branch: it is as unpredictable as the line. */
    ke = S.te[1] > S.te[0];
    kx = S.tx[1] < S.tx[0];
    return finish(res, P, L, q, S.te[ke], (int)S.je[ke], S.tx[kx], (int)S.jx[kx]);
}
#else
/* Four planes a block, in plain C. */
static int cb_portable(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                       const qbounds *q)
{
    double ae[4], be[4], ax[4], bx[4], te[4], tx[4];
    int je[4], jx[4], k, j, flag = 0, par = 0, stop = 0, best_e = 0, best_x = 0;
    const double px = L->p[0], py = L->p[1], pz = L->p[2];
    const double sx = L->s[0], sy = L->s[1], sz = L->s[2];
    const double t1g = L->t1 + q->gap, t0g = L->t0 - q->gap;
    for (k = 0; k < 4; k++) {
        ae[k] = ax[k] = 1;
        be[k] = -0.0;
        bx[k] = 0.0;
        je[k] = jx[k] = -1;
    }
    for (j = 0; j < P->nf4; j += 4) {
        for (k = 0; k < 4; k++) {
            double a = P->nd[j + k] - (P->nx[j + k] * px + P->ny[j + k] * py + P->nz[j + k] * pz);
            double b = P->nx[j + k] * sx + P->ny[j + k] * sy + P->nz[j + k] * sz;
            int ent = (b < 0) & (a * be[k] > ae[k] * b), ext = (b > 0) & (a * bx[k] < ax[k] * b);
            flag |= (fabs(b) < q->bth) & (fabs(a) < q->ath);
            par |= (b == 0) & (a < 0);
            ae[k] = ent ? a : ae[k];
            be[k] = ent ? b : be[k];
            je[k] = ent ? j + k : je[k];
            ax[k] = ext ? a : ax[k];
            bx[k] = ext ? b : bx[k];
            jx[k] = ext ? j + k : jx[k];
            stop |= (ae[k] * bx[k] - ax[k] * be[k] < q->gap * be[k] * bx[k]) |
                    (ae[k] < t1g * be[k]) | (ax[k] < t0g * bx[k]);
        }
        if (flag | par | stop) {
            if (flag)
                return exact_query(res, P, L);
            return miss(res);
        }
    }
    for (k = 0; k < 4; k++) {
        te[k] = ae[k] / be[k];
        tx[k] = ax[k] / bx[k];
    }
    for (k = 1; k < 4; k++) {
        if (te[k] > te[best_e])
            best_e = k;
        if (tx[k] < tx[best_x])
            best_x = k;
    }
    return finish(res, P, L, q, te[best_e], je[best_e], tx[best_x], jx[best_x]);
}
#endif

#if HAVE_AVX2_PATH
__attribute__((target("avx2,fma"))) static int cb_avx2(fsp_clip_result *res,
                                                        const fsp_clip_poly *P,
                                                        const fsp_clip_line *L,
                                                        const qbounds *q)
{
    const __m256d px = _mm256_set1_pd(L->p[0]), py = _mm256_set1_pd(L->p[1]),
                  pz = _mm256_set1_pd(L->p[2]);
    const __m256d sx = _mm256_set1_pd(L->s[0]), sy = _mm256_set1_pd(L->s[1]),
                  sz = _mm256_set1_pd(L->s[2]);
    const __m256d bth = _mm256_set1_pd(q->bth), ath = _mm256_set1_pd(q->ath);
    const __m256d gap = _mm256_set1_pd(q->gap), zero = _mm256_setzero_pd();
    const __m256d absmask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
    const __m256d four = _mm256_set1_pd(4.0);
    const __m256d t1g = _mm256_set1_pd(L->t1 + q->gap), t0g = _mm256_set1_pd(L->t0 - q->gap);
    __m256d ae = _mm256_set1_pd(1), be = _mm256_set1_pd(-0.0), ax = ae, bx = zero;
    __m256d je = _mm256_set1_pd(-1), jx = je, idx = _mm256_set_pd(3, 2, 1, 0);
    __m256d bad = zero, par = zero;
    double e4[4], x4[4], ie[4], ix[4];
    int j, k, be_ = 0, bx_ = 0;
    for (j = 0; j < P->nf4; j += 4) {
        __m256d nx = _mm256_load_pd(P->nx + j), ny = _mm256_load_pd(P->ny + j);
        __m256d nz = _mm256_load_pd(P->nz + j), nd = _mm256_load_pd(P->nd + j);
        __m256d a = _mm256_sub_pd(nd, _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(nx, px),
                                                                  _mm256_mul_pd(ny, py)),
                                                    _mm256_mul_pd(nz, pz)));
        __m256d b = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(nx, sx), _mm256_mul_pd(ny, sy)),
                                  _mm256_mul_pd(nz, sz));
        __m256d ent = _mm256_and_pd(_mm256_cmp_pd(b, zero, _CMP_LT_OQ),
                                    _mm256_cmp_pd(_mm256_mul_pd(a, be), _mm256_mul_pd(ae, b),
                                                  _CMP_GT_OQ));
        __m256d ext = _mm256_and_pd(_mm256_cmp_pd(b, zero, _CMP_GT_OQ),
                                    _mm256_cmp_pd(_mm256_mul_pd(a, bx), _mm256_mul_pd(ax, b),
                                                  _CMP_LT_OQ));
        __m256d m;
        ae = _mm256_blendv_pd(ae, a, ent);
        be = _mm256_blendv_pd(be, b, ent);
        je = _mm256_blendv_pd(je, idx, ent);
        ax = _mm256_blendv_pd(ax, a, ext);
        bx = _mm256_blendv_pd(bx, b, ext);
        jx = _mm256_blendv_pd(jx, idx, ext);
        bad = _mm256_or_pd(bad, _mm256_and_pd(
                                    _mm256_cmp_pd(_mm256_and_pd(b, absmask), bth, _CMP_LT_OQ),
                                    _mm256_cmp_pd(_mm256_and_pd(a, absmask), ath, _CMP_LT_OQ)));
        par = _mm256_or_pd(par, _mm256_and_pd(_mm256_cmp_pd(b, zero, _CMP_EQ_OQ),
                                              _mm256_cmp_pd(a, zero, _CMP_LT_OQ)));
        idx = _mm256_add_pd(idx, four);
        /* Early exit: within a lane the entry passed the exit, or left [t0, t1]. */
        m = _mm256_cmp_pd(_mm256_sub_pd(_mm256_mul_pd(ae, bx), _mm256_mul_pd(ax, be)),
                          _mm256_mul_pd(gap, _mm256_mul_pd(be, bx)), _CMP_LT_OQ);
        m = _mm256_or_pd(m, _mm256_cmp_pd(ae, _mm256_mul_pd(t1g, be), _CMP_LT_OQ));
        m = _mm256_or_pd(m, _mm256_cmp_pd(ax, _mm256_mul_pd(t0g, bx), _CMP_LT_OQ));
        if (_mm256_movemask_pd(_mm256_or_pd(_mm256_or_pd(m, par), bad))) {
            if (_mm256_movemask_pd(bad))
                return exact_query(res, P, L);
            return miss(res);
        }
    }
    _mm256_storeu_pd(e4, _mm256_div_pd(ae, be));
    _mm256_storeu_pd(x4, _mm256_div_pd(ax, bx));
    _mm256_storeu_pd(ie, je);
    _mm256_storeu_pd(ix, jx);
    for (k = 1; k < 4; k++) {
        if (e4[k] > e4[be_])
            be_ = k;
        if (x4[k] < x4[bx_])
            bx_ = k;
    }
    return finish(res, P, L, q, e4[be_], (int)ie[be_], x4[bx_], (int)ix[bx_]);
}

/* The AVX-512 path: one pass over every plane, eight at a time, without a branch, then
 * one certificate. Each plane's t = a/b is divided out (eight lanes a division); the sign
 * bit of b (not b < 0: b may be -0) makes the plane an entry or an exit, so a parallel
 * plane lands where it belongs (a/b = -inf entry or +inf exit: no constraint; +inf entry
 * or -inf exit: outside). The planes too close to call (|b| < bth and |a| < ath, as in
 * every method) are collected in one mask. At the end the decision is finish()'s: the
 * interval longer than gap is a hit, shorter than -gap a miss, and a hit needs its two
 * deciding parameters accurate; anything else goes to exact_query(). make_bounds() is
 * inline and has no division: fsp_clip_build precomputed ath and the gap times |s|_1 as
 * linear functions of |p|_1.
 * Up to 16 planes (the workspace pads the planes to 16 at least) the two blocks stay in
 * registers and the best entry is found after the pass, as the first lane of either block
 * whose t equals the maximum; above, lanes keep their best entry and exit and the plane.
 * No early exit, and the bounding-sphere test only above SPHERE_N facets: below, the
 * whole pass costs less than a mispredicted branch on them. */
#define SPHERE_N 64

#if HAVE_AVX2_PATH
/* What the passes need of the line: p and s, the thresholds, cb512_accurate()'s ea2 and
 * eb2, |s|_1 and the gap times |s|_1. */
typedef struct cb512_line {
    __m512d px, py, pz, sx, sy, sz, bth, ath, ea2, eb2;
    double s1, gaps;
} cb512_line;

/* The line's constants, or 0 when it is a point (the exact path takes those). */
__attribute__((target("avx512f"), always_inline)) static inline int
cb512_setup(cb512_line *C, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    /* check_line() and is_point() on p, s, t0, t1 as one vector of eight. */
    const __m512d line = _mm512_loadu_pd(L->p);
    const __mmask8 finite = _mm512_mask_cmp_pd_mask(0x3f, _mm512_abs_pd(line),
                                                    _mm512_set1_pd(DBL_MAX), _CMP_LE_OQ);
    const __mmask8 szero = _mm512_mask_cmp_pd_mask(0x38, line, _mm512_setzero_pd(), _CMP_EQ_OQ);
    const double p1 = fabs(L->p[0]) + fabs(L->p[1]) + fabs(L->p[2]);
    const double c = 1.0 / (1e-12 - 2 * UNIT); /* 1 / cb512_accurate()'s c */
    assert(finite == 0x3f && L->t0 <= L->t1);
    (void)finite;
    C->s1 = fabs(L->s[0]) + fabs(L->s[1]) + fabs(L->s[2]);
    C->ea2 = _mm512_set1_pd(2 * c * 8 * UNIT * (P->dmax + p1));
    C->eb2 = _mm512_set1_pd(2 * c * 8 * UNIT * C->s1);
    C->gaps = P->gap0 + P->gap1 * p1 + 64 * DBL_MIN * C->s1;
    C->px = _mm512_set1_pd(L->p[0]);
    C->py = _mm512_set1_pd(L->p[1]);
    C->pz = _mm512_set1_pd(L->p[2]);
    C->sx = _mm512_set1_pd(L->s[0]);
    C->sy = _mm512_set1_pd(L->s[1]);
    C->sz = _mm512_set1_pd(L->s[2]);
    C->bth = _mm512_set1_pd(BETA * C->s1);
    C->ath = _mm512_set1_pd(P->ath0 + P->ath1 * p1);
    return szero != 0x38;
}

/* One block of eight planes from j: a = d - n . p and b = n . s, and t = a / b returned;
 * *neg: the lanes with the sign bit of b set; *bad gains the lanes too close to call. */
__attribute__((target("avx512f"), always_inline)) static inline __m512d
cb512_block(__m512d *b, __mmask8 *neg, __mmask8 *bad, const fsp_clip_poly *P,
            const cb512_line *C, int j)
{
    const __m512d nx = _mm512_load_pd(P->nx + j), ny = _mm512_load_pd(P->ny + j);
    const __m512d nz = _mm512_load_pd(P->nz + j), nd = _mm512_load_pd(P->nd + j);
    const __m512d a = _mm512_sub_pd(
        nd, _mm512_fmadd_pd(nz, C->pz, _mm512_fmadd_pd(ny, C->py, _mm512_mul_pd(nx, C->px))));
    *b = _mm512_fmadd_pd(nz, C->sz, _mm512_fmadd_pd(ny, C->sy, _mm512_mul_pd(nx, C->sx)));
    *neg = _mm512_test_epi64_mask(_mm512_castpd_si512(*b),
                                  _mm512_set1_epi64((long long)0x8000000000000000ULL));
    *bad |= _mm512_mask_cmp_pd_mask(_mm512_cmp_pd_mask(_mm512_abs_pd(*b), C->bth, _CMP_LT_OQ),
                                    _mm512_abs_pd(a), C->ath, _CMP_LT_OQ);
    return _mm512_div_pd(a, *b);
}

/* The lanes where 2 (ea + |t| eb) <= c max(1, |t|) |b| with c = 1e-12 - 2u: accurate()
 * for every lane at once, a little stronger than its 2 (ea + |t| eb) + 2u |t| |b| <=
 * 1e-12 max(1, |t|) |b|. ea2 = 2 ea / c and eb2 = 2 eb / c. */
__attribute__((target("avx512f"), always_inline)) static inline __mmask8
cb512_accurate(__m512d t, __m512d b, __m512d ea2, __m512d eb2)
{
    __m512d at = _mm512_abs_pd(t);
    return _mm512_cmp_pd_mask(_mm512_fmadd_pd(at, eb2, ea2),
                              _mm512_mul_pd(_mm512_max_pd(at, _mm512_set1_pd(1.0)),
                                            _mm512_abs_pd(b)),
                              _CMP_LE_OQ);
}

/* The maximum (minimum) of the eight lanes, in every lane. */
__attribute__((target("avx512f"), always_inline)) static inline __m512d cb512_allmax(__m512d v)
{
    v = _mm512_max_pd(v, _mm512_shuffle_f64x2(v, v, 0x4e));
    v = _mm512_max_pd(v, _mm512_shuffle_f64x2(v, v, 0xb1));
    return _mm512_max_pd(v, _mm512_permute_pd(v, 0x55));
}

__attribute__((target("avx512f"), always_inline)) static inline __m512d cb512_allmin(__m512d v)
{
    v = _mm512_min_pd(v, _mm512_shuffle_f64x2(v, v, 0x4e));
    v = _mm512_min_pd(v, _mm512_shuffle_f64x2(v, v, 0xb1));
    return _mm512_min_pd(v, _mm512_permute_pd(v, 0x55));
}

/* finish() for the passes, without a branch on the hit: it is unpredictable, and a
 * mispredicted branch at the end of the pass would cost the latency of the whole pass.
 * The tests are paired SSE comparisons whose sign masks are combined as bits (the
 * compiler turns comparisons of doubles into jumps and flag moves). A miss is sure when
 * the interval is shorter than -gap (an infinite best entry or exit there is a plane the
 * line runs parallel to, outside); a hit needs finite parameters, accurate ones where a
 * plane decides them (acc_e, acc_x). Returns the hit, or -1 for the exact path. */
__attribute__((target("avx512f"), always_inline)) static inline int
cb512_finish(fsp_clip_result *res, const fsp_clip_line *L, const cb512_line *C, double e,
             double x, int fe, int fx, int acc_e, int acc_x, int bad)
{
    const __m128d ev = _mm_set_sd(e), xv = _mm_set_sd(x);
    const __m128d t0v = _mm_set_sd(L->t0), t1v = _mm_set_sd(L->t1);
    const __m128d lov = _mm_max_sd(t0v, ev), hiv = _mm_min_sd(t1v, xv);
    /* The interval's length times |s|_1 against the gap times |s|_1. */
    const __m128d ds = _mm_mul_sd(_mm_sub_sd(hiv, lov), _mm_set_sd(C->s1));
    const __m128d sgn = _mm_set_pd(-0.0, 0.0);
    /* bit 0: the hit; bit 1: the miss. */
    const int hm = _mm_movemask_pd(
        _mm_cmpgt_pd(_mm_xor_pd(_mm_unpacklo_pd(ds, ds), sgn), _mm_set1_pd(C->gaps)));
    /* bits 0, 1: e and x finite (e > -inf, -x > -inf). */
    const int fin = _mm_movemask_pd(
        _mm_cmpgt_pd(_mm_xor_pd(_mm_unpacklo_pd(ev, xv), sgn), _mm_set1_pd(-INFINITY)));
    /* bits 0, 1: t0 >= e (the query starts inside), x >= t1 (it ends inside). */
    const int in = _mm_movemask_pd(_mm_cmpge_pd(_mm_unpacklo_pd(t0v, xv),
                                                _mm_unpacklo_pd(ev, t1v)));
    const int hit = hm & 1, acc = in | acc_e | acc_x << 1;
    const __m128d hmask = _mm_castsi128_pd(_mm_set1_epi64x(-(long long)hit));
    if (bad || !((hm >> 1) | (hit & (fin == 3) & (acc == 3))))
        return -1;
    res->hit = hit;
    _mm_store_sd(&res->t_in, _mm_and_pd(lov, hmask));
    _mm_store_sd(&res->t_out, _mm_and_pd(hiv, hmask));
    res->facet_in = fe | -(in & 1) | (hit - 1);
    res->facet_out = fx | -(in >> 1) | (hit - 1);
    return hit;
}

/* At most 16 planes. */
__attribute__((target("avx512f"), noinline)) static int
cb512_small(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    cb512_line C;
    __m512d b0, b1, t0, t1, te, tx;
    __mmask8 n0, n1, bad = 0;
    __mmask16 me, mx, ok;
    if (!cb512_setup(&C, P, L))
        return -1;
    t0 = cb512_block(&b0, &n0, &bad, P, &C, 0);
    t1 = cb512_block(&b1, &n1, &bad, P, &C, 8);
    te = _mm512_mask_mov_pd(_mm512_set1_pd(-INFINITY), n0, t0);
    te = cb512_allmax(_mm512_mask_max_pd(te, n1, te, t1));
    tx = _mm512_mask_mov_pd(_mm512_set1_pd(INFINITY), (__mmask8)~n0, t0);
    tx = cb512_allmin(_mm512_mask_min_pd(tx, (__mmask8)~n1, tx, t1));
    /* The lanes at the best entry (exit), and whether their parameters are accurate. */
    me = _mm512_kunpackb(_mm512_mask_cmp_pd_mask(n1, t1, te, _CMP_EQ_OQ),
                         _mm512_mask_cmp_pd_mask(n0, t0, te, _CMP_EQ_OQ));
    mx = _mm512_kunpackb(_mm512_mask_cmp_pd_mask((__mmask8)~n1, t1, tx, _CMP_EQ_OQ),
                         _mm512_mask_cmp_pd_mask((__mmask8)~n0, t0, tx, _CMP_EQ_OQ));
    ok = _mm512_kunpackb(cb512_accurate(t1, b1, C.ea2, C.eb2),
                         cb512_accurate(t0, b0, C.ea2, C.eb2));
    /* No lane matches only when one is NaN (too close to call): any plane will do then. */
    return cb512_finish(res, L, &C, _mm512_cvtsd_f64(te), _mm512_cvtsd_f64(tx),
                        __builtin_ctz((unsigned)me | 0x8000u),
                        __builtin_ctz((unsigned)mx | 0x8000u),
                        _mm512_kortestz(_mm512_kandn(ok, me), _mm512_kandn(ok, me)),
                        _mm512_kortestz(_mm512_kandn(ok, mx), _mm512_kandn(ok, mx)), bad);
}

/* Any number of planes. */
__attribute__((target("avx512f"), noinline)) static int
cb512_large(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    cb512_line C;
    __m512d te = _mm512_set1_pd(-INFINITY), tx = _mm512_set1_pd(INFINITY);
    __m512d je = _mm512_setzero_pd(), jx = je, be = je, bx = je;
    __m512d idx = _mm512_set_pd(7, 6, 5, 4, 3, 2, 1, 0), E, X;
    __mmask8 bad = 0, me, mx;
    int j;
    if (!cb512_setup(&C, P, L))
        return -1;
    if (P->nf > SPHERE_N && outside_sphere(P, L))
        return miss(res);
    for (j = 0; j < P->nf8; j += 8) {
        __m512d b;
        __mmask8 neg, ge, lx;
        __m512d t = cb512_block(&b, &neg, &bad, P, &C, j);
        ge = _mm512_mask_cmp_pd_mask(neg, t, te, _CMP_GT_OQ);
        lx = _mm512_mask_cmp_pd_mask((__mmask8)~neg, t, tx, _CMP_LT_OQ);
        te = _mm512_mask_mov_pd(te, ge, t);
        je = _mm512_mask_mov_pd(je, ge, idx);
        be = _mm512_mask_mov_pd(be, ge, b);
        tx = _mm512_mask_mov_pd(tx, lx, t);
        jx = _mm512_mask_mov_pd(jx, lx, idx);
        bx = _mm512_mask_mov_pd(bx, lx, b);
        idx = _mm512_add_pd(idx, _mm512_set1_pd(8.0));
    }
    /* The lanes holding the best entry (exit), and whether their parameters are
     * accurate; the first one's plane moved to lane 0 (there is one: no lane is NaN). */
    E = cb512_allmax(te);
    X = cb512_allmin(tx);
    me = _mm512_cmp_pd_mask(te, E, _CMP_EQ_OQ);
    mx = _mm512_cmp_pd_mask(tx, X, _CMP_EQ_OQ);
    return cb512_finish(
        res, L, &C, _mm512_cvtsd_f64(E), _mm512_cvtsd_f64(X),
        (int)_mm512_cvtsd_f64(_mm512_permutexvar_pd(
            _mm512_set1_epi64(__builtin_ctz((unsigned)me | 128u)), je)),
        (int)_mm512_cvtsd_f64(_mm512_permutexvar_pd(
            _mm512_set1_epi64(__builtin_ctz((unsigned)mx | 128u)), jx)),
        (me & ~cb512_accurate(te, be, C.ea2, C.eb2)) == 0,
        (mx & ~cb512_accurate(tx, bx, C.ea2, C.eb2)) == 0, bad);
}
#endif

static int have_avx2(void)
{
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}
#endif

int fsp_clip_simd_avx512(void)
{
#if HAVE_AVX2_PATH
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") != 0;
#else
    return 0;
#endif
}

#if HAVE_AVX2_PATH
/* The AVX-512 path for callers: the pass, then zmm16..31 cleared and vzeroupper. The pass
 * uses zmm16..31, which vzeroupper leaves dirty, and dirty upper state made the caller's
 * later non-VEX SSE code (measured: the textbook Cyrus-Beck, 2.7x slower at 256 facets)
 * merge into the full registers. */
__attribute__((target("avx512f"), noinline)) static int cb_avx512(fsp_clip_result *res,
                                                                   const fsp_clip_poly *P,
                                                                   const fsp_clip_line *L)
{
    int r = P->nf8 <= 16 ? cb512_small(res, P, L) : cb512_large(res, P, L);
    __asm__ volatile("vpxord %%zmm16, %%zmm16, %%zmm16\n\tvpxord %%zmm17, %%zmm17, %%zmm17\n\t"
                     "vpxord %%zmm18, %%zmm18, %%zmm18\n\tvpxord %%zmm19, %%zmm19, %%zmm19\n\t"
                     "vpxord %%zmm20, %%zmm20, %%zmm20\n\tvpxord %%zmm21, %%zmm21, %%zmm21\n\t"
                     "vpxord %%zmm22, %%zmm22, %%zmm22\n\tvpxord %%zmm23, %%zmm23, %%zmm23\n\t"
                     "vpxord %%zmm24, %%zmm24, %%zmm24\n\tvpxord %%zmm25, %%zmm25, %%zmm25\n\t"
                     "vpxord %%zmm26, %%zmm26, %%zmm26\n\tvpxord %%zmm27, %%zmm27, %%zmm27\n\t"
                     "vpxord %%zmm28, %%zmm28, %%zmm28\n\tvpxord %%zmm29, %%zmm29, %%zmm29\n\t"
                     "vpxord %%zmm30, %%zmm30, %%zmm30\n\tvpxord %%zmm31, %%zmm31, %%zmm31\n\t"
                     "vzeroupper" ::: "memory");
    return r >= 0 ? r : exact_query(res, P, L);
}
#endif

int fsp_clip_simd_avx2(void)
{
#if HAVE_AVX2_PATH
    return have_avx2();
#else
    return 0;
#endif
}

fsp_clip_simd fsp_clip_simd_path(const fsp_clip_poly *poly)
{
    assert(poly);
    return poly->avx512 ? FSP_CLIP_SIMD_AVX512
           : poly->avx2 ? FSP_CLIP_SIMD_AVX2
                        : FSP_CLIP_SIMD_PORTABLE;
}

int fsp_clip_cyrus_beck_simd(fsp_clip_result *res, const fsp_clip_poly *P,
                             const fsp_clip_line *L)
{
    qbounds q;
    assert(res && P);
#if HAVE_AVX2_PATH
    if (P->avx512)
        return cb_avx512(res, P, L); /* checks the line itself */
#endif
    check_line(L);
    if (is_point(L))
        return exact_query(res, P, L);
    if (outside_sphere(P, L))
        return miss(res);
    make_bounds(&q, P, L);
#if HAVE_AVX2_PATH
    if (P->avx2)
        return cb_avx2(res, P, L, &q);
#endif
    return cb_portable(res, P, L, &q);
}

/* ------------------------------------------------------------ dual-plane methods */

/* Two unit normals u1, u2 with s, u1, u2 orthogonal: the line is {σ1 = 0} ∩ {σ2 = 0},
 * σi(x) = ui · x - oi. ρ1 = {σ1 = 0} passes through the vertex centroid g (or, for a line
 * passing within 1e-3 R of g, close to it), so it always cuts the polyhedron properly.
 * delta is the margin of decisions on σ values for this line: the polyhedron's plus the
 * rounding of σ, which grows with the distance of p from the polyhedron. */
typedef struct duals {
    double u1[3], u2[3], o1, o2, delta;
} duals;

static void cross(double r[3], const double a[3], const double b[3])
{
    r[0] = a[1] * b[2] - a[2] * b[1];
    r[1] = a[2] * b[0] - a[0] * b[2];
    r[2] = a[0] * b[1] - a[1] * b[0];
}

static double norm3(const double a[3])
{
    return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
}

static void make_duals(duals *D, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    double e[3] = { 0, 0, 0 }, w[3], q[3], n, ss, tc, s1, p1;
    int m = 0, i;
    ss = L->s[0] * L->s[0] + L->s[1] * L->s[1] + L->s[2] * L->s[2];
    tc = ((P->g[0] - L->p[0]) * L->s[0] + (P->g[1] - L->p[1]) * L->s[1] +
          (P->g[2] - L->p[2]) * L->s[2]) / ss;
    for (i = 0; i < 3; i++) {
        q[i] = L->p[i] + tc * L->s[i]; /* the point of the line nearest g */
        w[i] = P->g[i] - q[i];
    }
    cross(D->u1, L->s, w);
    n = norm3(D->u1);
    if (!(n > 1e-3 * P->radius * sqrt(ss))) {
        for (i = 1; i < 3; i++)
            if (fabs(L->s[i]) < fabs(L->s[m]))
                m = i;
        e[m] = 1;
        cross(D->u1, L->s, e);
        n = norm3(D->u1);
    }
    for (i = 0; i < 3; i++)
        D->u1[i] /= n;
    cross(D->u2, L->s, D->u1);
    n = norm3(D->u2);
    for (i = 0; i < 3; i++)
        D->u2[i] /= n;
    D->o1 = D->u1[0] * q[0] + D->u1[1] * q[1] + D->u1[2] * q[2];
    D->o2 = D->u2[0] * q[0] + D->u2[1] * q[1] + D->u2[2] * q[2];
    s1 = fabs(L->s[0]) + fabs(L->s[1]) + fabs(L->s[2]);
    p1 = fabs(L->p[0]) + fabs(L->p[1]) + fabs(L->p[2]);
    D->delta = P->delta + 64 * UNIT * (p1 + fabs(tc) * s1 + P->vmax1);
}

static double sig(const double u[3], double o, const fsp_clip_poly *P, int v)
{
    const fsp_real *x = P->va + 4 * v;
    return u[0] * x[0] + u[1] * x[1] + u[2] * x[2] - o;
}

/* σ2 where edge a-b crosses σ1 = 0 (σ1 of a and b on different sides); symmetric in a, b. */
static double crossing(double s1a, double s2a, double s1b, double s2b)
{
    return (s2a * s1b - s2b * s1a) / (s1b - s1a);
}

/* Ends a dual-plane search that found the facets fa, fb containing the line points
 * (or none): orders them by n · s and finishes through their planes. */
static int dual_finish(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                       int fa, int fb)
{
    qbounds q;
    const fsp_real *na, *nb;
    double aa, ba, ab, bb;
    make_bounds(&q, P, L);
    na = P->pl + 4 * fa;
    nb = P->pl + 4 * fb;
    ba = na[0] * L->s[0] + na[1] * L->s[1] + na[2] * L->s[2];
    bb = nb[0] * L->s[0] + nb[1] * L->s[1] + nb[2] * L->s[2];
    aa = na[3] - (na[0] * L->p[0] + na[1] * L->p[1] + na[2] * L->p[2]);
    ab = nb[3] - (nb[0] * L->p[0] + nb[1] * L->p[1] + nb[2] * L->p[2]);
    if (ba > q.bth && bb < -q.bth)
        return finish(res, P, L, &q, ab / bb, fb, aa / ba, fa);
    if (ba < -q.bth && bb > q.bth)
        return finish(res, P, L, &q, aa / ba, fa, ab / bb, fb);
    return exact_query(res, P, L);
}

/* The facet search shared by methods 3 and 4: s1 holds σ1 of every vertex; s2 holds σ2
 * of every vertex (method 3) or is NULL (method 4: σ2 at crossing edges only). */
static int dual_search(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                       const duals *D, const double *s1, const double *s2)
{
    int f, found[2], nfound = 0;
    const double delta = D->delta;
    for (f = 0; f < P->nf && nfound < 2; f++) {
        int k0 = P->fstart[f], k1 = P->fstart[f + 1], c, npos = 0, nx = 0;
        double x[2];
        for (c = k0; c < k1; c++)
            npos += s1[P->fv[c]] >= 0;
        if (npos == 0 || npos == k1 - k0)
            continue;
        if (s2) { /* quick reject: all σ2 clearly on one side */
            int p2 = 0, n2 = 0;
            for (c = k0; c < k1; c++) {
                double v = s2[P->fv[c]];
                p2 += v > delta;
                n2 += v < -delta;
            }
            if (p2 == k1 - k0 || n2 == k1 - k0)
                continue;
        }
        for (c = k0; c < k1; c++) {
            int a = P->fv[c], b = P->fv[c + 1 == k1 ? k0 : c + 1];
            if ((s1[a] >= 0) != (s1[b] >= 0)) {
                double s2a = s2 ? s2[a] : sig(D->u2, D->o2, P, a);
                double s2b = s2 ? s2[b] : sig(D->u2, D->o2, P, b);
                if (nx == 2)
                    return exact_query(res, P, L);
                x[nx++] = crossing(s1[a], s2a, s1[b], s2b);
            }
        }
        if (nx != 2 || fabs(x[0]) < delta || fabs(x[1]) < delta)
            return exact_query(res, P, L);
        if ((x[0] > 0) != (x[1] > 0))
            found[nfound++] = f;
    }
    if (nfound == 0)
        return miss(res);
    if (nfound == 1)
        return exact_query(res, P, L);
    return dual_finish(res, P, L, found[0], found[1]);
}

static double *scratch_reals(void *scratch)
{
    uintptr_t p = (uintptr_t)scratch;
    p = (p + 31u) & ~(uintptr_t)31u;
    return (double *)(void *)p;
}

int fsp_clip_dual_plane(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                        void *scratch)
{
    duals D;
    double *s1, *s2;
    int v, near = 0;
    assert(res && P && scratch);
    check_line(L);
    if (is_point(L))
        return exact_query(res, P, L);
    if (outside_sphere(P, L))
        return miss(res);
    make_duals(&D, P, L);
    s1 = scratch_reals(scratch);
    s2 = s1 + P->nv;
    for (v = 0; v < P->nv; v++) {
        s1[v] = D.u1[0] * P->vx[v] + D.u1[1] * P->vy[v] + D.u1[2] * P->vz[v] - D.o1;
        s2[v] = D.u2[0] * P->vx[v] + D.u2[1] * P->vy[v] + D.u2[2] * P->vz[v] - D.o2;
        near |= (fabs(s1[v]) < D.delta) & (fabs(s2[v]) < D.delta);
    }
    if (near) /* a vertex on the line: its side of ρ1 decides */
        return exact_query(res, P, L);
    return dual_search(res, P, L, &D, s1, s2);
}

int fsp_clip_dual_plane_cut(fsp_clip_result *res, const fsp_clip_poly *P,
                            const fsp_clip_line *L, void *scratch)
{
    duals D;
    double *s1;
    int v, near = 0;
    assert(res && P && scratch);
    check_line(L);
    if (is_point(L))
        return exact_query(res, P, L);
    if (outside_sphere(P, L))
        return miss(res);
    make_duals(&D, P, L);
    s1 = scratch_reals(scratch);
    for (v = 0; v < P->nv; v++) {
        s1[v] = D.u1[0] * P->vx[v] + D.u1[1] * P->vy[v] + D.u1[2] * P->vz[v] - D.o1;
        near |= fabs(s1[v]) < D.delta;
    }
    if (near) /* a vertex on ρ1: is it on the line? */
        for (v = 0; v < P->nv; v++)
            if (fabs(s1[v]) < D.delta && fabs(sig(D.u2, D.o2, P, v)) < D.delta)
                return exact_query(res, P, L);
    return dual_search(res, P, L, &D, s1, NULL);
}

/* ------------------------------------------------------- 5. walk along the section */

/* A walker on the section polygon P ∩ ρ1: the half-edge h across ρ1 by which it enters
 * the facet cfacet[h], σ1 and σ2 at the edge's ends a = fv[h] and b = fv[cnext[h]], and
 * x = σ2 where the edge crosses ρ1. */
typedef struct walker {
    int h;
    double s1a, s2a, s1b, s2b, x;
} walker;

/* The walker on half-edge h (which crosses ρ1): its σ values, and x. Returns 0, or -2 when
 * an end lies on the line or the crossing is too close to the line to call. */
static int walker_at(walker *w, const fsp_clip_poly *P, const duals *D, int h)
{
    const double delta = D->delta;
    int a = P->fv[h], b = P->fv[P->cnext[h]];
    w->h = h;
    w->s1a = sig(D->u1, D->o1, P, a);
    w->s2a = sig(D->u2, D->o2, P, a);
    w->s1b = sig(D->u1, D->o1, P, b);
    w->s2b = sig(D->u2, D->o2, P, b);
    if ((fabs(w->s1a) < delta && fabs(w->s2a) < delta) ||
        (fabs(w->s1b) < delta && fabs(w->s2b) < delta))
        return -2; /* a vertex on the line */
    w->x = crossing(w->s1a, w->s2a, w->s1b, w->s2b);
    return fabs(w->x) < delta ? -2 : 0;
}

/* The walker's facet: its other edge across ρ1. Returns the facet when σ2 changes sign
 * between the two crossings (the line passes through the facet), -2 when a decision is
 * too close, else moves the walker through that edge into the next facet and returns -3.
 * The entering edge's σ values are reused, so a triangle costs two σ evaluations. */
static int walk_step(walker *w, const fsp_clip_poly *P, const duals *D)
{
    const double delta = D->delta;
    int g = P->cnext[w->h], first = 1, n;
    double s1a = w->s1b, s2a = w->s2b, s1b, s2b = 0, xg;
    for (;;) {
        n = P->cnext[g];
        if (n == w->h) { /* the closing edge ends where the entering edge starts */
            s1b = w->s1a;
            s2b = w->s2a;
            break;
        }
        s1b = sig(D->u1, D->o1, P, P->fv[n]);
        if ((s1a >= 0) != (s1b >= 0)) {
            s2b = sig(D->u2, D->o2, P, P->fv[n]);
            break;
        }
        g = n;
        s1a = s1b;
        first = 0;
    }
    if ((s1a >= 0) == (s1b >= 0))
        return -2; /* no second crossing: inconsistent */
    if (!first)
        s2a = sig(D->u2, D->o2, P, P->fv[g]);
    if ((fabs(s1a) < delta && fabs(s2a) < delta) || (fabs(s1b) < delta && fabs(s2b) < delta))
        return -2; /* a vertex on the line */
    xg = crossing(s1a, s2a, s1b, s2b);
    if (fabs(xg) < delta)
        return -2;
    if ((w->x > 0) != (xg > 0))
        return P->cfacet[w->h];
    /* Into the next facet through the twin of g, which runs from fv[n] to fv[g]. */
    w->h = P->twin[g];
    w->s1a = s1b;
    w->s2a = s2b;
    w->s1b = s1a;
    w->s2b = s2a;
    w->x = xg;
    return -3;
}

/* The walker that starts on the same crossing edge, into the facet on its other side. */
static walker walker_back(const walker *w, const fsp_clip_poly *P)
{
    walker r;
    r.h = P->twin[w->h];
    r.s1a = w->s1b;
    r.s2a = w->s2b;
    r.s1b = w->s1a;
    r.s2b = w->s2a;
    r.x = w->x;
    return r;
}

/* Walks round the section from a crossing edge to the nearer facet the line passes
 * through: a facet each way, then on in the direction where σ2 came nearer 0 (on a convex
 * section σ2 runs monotonically between its maximum and its minimum, so that way leads
 * to a crossing of σ2 = 0 without turning back, when there is one). Returns the facet;
 * -1 when the walker reaches the other one with none (every facet of the section
 * examined: the line misses it); -2 when a decision is too close. On a return >= 0,
 * *other is a walker going on the other way from the start, towards the second facet. */
static int walk_near(walker *other, const fsp_clip_poly *P, const duals *D, const walker *w)
{
    walker ww[2];
    int k, steps;
    ww[0] = *w;
    ww[1] = walker_back(w, P);
    for (k = 0; k < 2; k++) {
        int r = walk_step(&ww[k], P, D);
        if (r >= 0) {
            *other = ww[1 - k];
            return r;
        }
        if (r == -2)
            return -2;
    }
    k = fabs(ww[0].x) <= fabs(ww[1].x) ? 0 : 1;
    *other = ww[1 - k];
    for (steps = 0; steps <= P->ni; steps++) {
        /* About to enter the facet the other walker would: the last one to examine. */
        int last = P->cfacet[ww[k].h] == P->cfacet[other->h];
        int r = walk_step(&ww[k], P, D);
        if (r >= 0 || r == -2)
            return r;
        if (last)
            return -1;
    }
    return -2;
}

/* Walks one walker on to the facet the line passes through other than `not`. */
static int walk_on(walker *w, const fsp_clip_poly *P, const duals *D, int not)
{
    int steps;
    for (steps = 0; steps <= P->ni; steps++) {
        int r = walk_step(w, P, D);
        if (r >= 0 && r != not)
            return r;
        if (r != -3)
            return -2; /* too close, or `not` again: inconsistent */
    }
    return -2;
}

/* Descends |σ1| over the vertex graph from vertex v until an edge crosses ρ1 (a linear
 * function has no local minimum on a convex polyhedron other than the global one): puts
 * the walker on that edge and returns 0 (or -2 from walker_at); 1 when ρ1 misses the
 * polyhedron; -2 when that is too close to call. */
static int descend(walker *w, const fsp_clip_poly *P, const duals *D, int v)
{
    double sv = sig(D->u1, D->o1, P, v);
    int steps;
    for (steps = 0; steps <= P->nv; steps++) {
        int best = -1, h, h0, cls = sv >= 0;
        double bs = fabs(sv);
        h = h0 = P->vcorner[v];
        do {
            int u = P->fv[P->cnext[h]];
            double su = sig(D->u1, D->o1, P, u);
            if ((su >= 0) != cls)
                return walker_at(w, P, D, h);
            if (fabs(su) < bs) {
                bs = fabs(su);
                best = u;
            }
            h = P->twin[P->cprev[h]];
        } while (h != h0);
        if (best < 0)
            return fabs(sv) > D->delta ? 1 : -2;
        v = best;
        sv = sig(D->u1, D->o1, P, v);
    }
    return -2;
}

/* The direction map's cell of direction d (not 0): the cube face of d's largest
 * component, then a cmk x cmk grid on the face. */
static int cmap_cell(const fsp_clip_poly *P, const double d[3])
{
    double ax = fabs(d[0]), ay = fabs(d[1]), az = fabs(d[2]), m, u, v;
    int face, k = P->cmk, i, j;
    if (ax >= ay && ax >= az) {
        face = d[0] < 0;
        m = ax;
        u = d[1];
        v = d[2];
    } else if (ay >= az) {
        face = 2 + (d[1] < 0);
        m = ay;
        u = d[2];
        v = d[0];
    } else {
        face = 4 + (d[2] < 0);
        m = az;
        u = d[0];
        v = d[1];
    }
    if (!(m > 0))
        return 0;
    i = (int)((u / m + 1) * 0.5 * k);
    j = (int)((v / m + 1) * 0.5 * k);
    i = i < 0 ? 0 : i >= k ? k - 1 : i;
    j = j < 0 ? 0 : j >= k ? k - 1 : j;
    return (face * k + i) * k + j;
}

int fsp_clip_walk(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    duals D;
    walker wa, wb, oa, ob;
    int i, r, fa, fb, start[2];
    double w[3], ss, ws, tm, h2, h;
    assert(res && P);
    check_line(L);
    if (is_point(L))
        return exact_query(res, P, L);
    if (outside_sphere(P, L) || outside_box(P, L))
        return miss(res);
    make_duals(&D, P, L);
    /* Two starts: the vertices the direction map gives where the line meets the bounding
     * sphere, near where it enters and where it leaves the polyhedron when it hits. */
    ss = L->s[0] * L->s[0] + L->s[1] * L->s[1] + L->s[2] * L->s[2];
    for (i = 0; i < 3; i++)
        w[i] = P->c[i] - L->p[i];
    ws = w[0] * L->s[0] + w[1] * L->s[1] + w[2] * L->s[2];
    tm = ws / ss;
    h2 = (P->radius * P->radius - (w[0] * w[0] + w[1] * w[1] + w[2] * w[2] - ws * tm)) / ss;
    h = h2 > 0 ? sqrt(h2) : 0;
    for (r = 0; r < 2; r++) {
        double t = r ? tm + h : tm - h, d[3];
        for (i = 0; i < 3; i++)
            d[i] = L->p[i] + t * L->s[i] - P->c[i];
        start[r] = P->cmap[cmap_cell(P, d)];
    }
    /* From the first start, the nearer of the facets the line passes through. */
    r = descend(&wa, P, &D, start[0]);
    if (r != 0)
        return r == 1 ? miss(res) : exact_query(res, P, L);
    fa = walk_near(&oa, P, &D, &wa);
    if (fa == -1)
        return miss(res);
    if (fa < 0)
        return exact_query(res, P, L);
    /* From the second, the nearer again. When that is the first one (or the second start
     * is no help: a vertex near the line lies at one of the two facets, where the walk
     * meets it too), the walker from the first start that went the other way goes on to
     * the second. */
    r = descend(&wb, P, &D, start[1]);
    fb = r == 0 ? walk_near(&ob, P, &D, &wb) : -2;
    if (fb < 0 || fb == fa)
        fb = walk_on(&oa, P, &D, fa);
    if (fb < 0)
        return exact_query(res, P, L);
    return dual_finish(res, P, L, fa, fb);
}

/* ------------------------------------------------------------------ dispatching */

int fsp_clip_run(fsp_clip_result *res, fsp_clip_method method, const fsp_clip_poly *poly,
                 const fsp_clip_line *line, void *scratch)
{
    switch (method) {
    case FSP_CLIP_CYRUS_BECK_SCALAR: return fsp_clip_cyrus_beck(res, poly, line);
    case FSP_CLIP_CYRUS_BECK_SIMD: return fsp_clip_cyrus_beck_simd(res, poly, line);
    case FSP_CLIP_DUAL_PLANE: return fsp_clip_dual_plane(res, poly, line, scratch);
    case FSP_CLIP_DUAL_PLANE_CUT: return fsp_clip_dual_plane_cut(res, poly, line, scratch);
    case FSP_CLIP_WALK: return fsp_clip_walk(res, poly, line);
    case FSP_CLIP_EXACT: return fsp_clip_exact(res, poly, line);
    default: assert(!"bad fsp_clip_method"); return 0;
    }
}

const char *fsp_clip_method_name(fsp_clip_method method)
{
    static const char *const names[FSP_CLIP_METHOD_COUNT] = {
        "cyrus_beck_scalar", "cyrus_beck_simd", "dual_plane", "dual_plane_cut", "walk", "exact"
    };
    if ((int)method < 0 || method >= FSP_CLIP_METHOD_COUNT)
        return NULL;
    return names[method];
}
