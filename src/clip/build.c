/* src/clip/build.c — the workspace of a polyhedron and fsp_clip_build in its steps: the
 * input's checks, the half-edges, the vertex bounds and Euler's formula, the planes, local
 * convexity, the error bounds' constants and the walk's direction map. */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "clip_int.h"
#include "../text_int.h"

#define BETA FSPI_CLIP_BETA
#define UNIT FSPI_CLIP_UNIT


/* ---------------------------------------------------------------- workspace layout */

typedef struct layout {
    size_t off_poly, off_soa, off_pl, off_v, off_fstart, off_fv, off_twin, off_cfacet,
        off_vcorner, off_cmap, off_va, off_next, off_hash, off_wpl, off_wstart, off_wadj,
        off_wid, off_wflat,
        total;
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
    /* The direction map: about a facet a cell. */
    L->cmk = 1;
    while (6 * L->cmk * L->cmk < nf)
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
    L->off_hash = o; o = up(o + (size_t)h * sizeof(int));
    L->off_wpl = o; o = up(o + 4 * (size_t)nf * sizeof(fsp_real));
    L->off_wstart = o; o = up(o + ((size_t)nf + 1) * sizeof(int));
    L->off_wadj = o; o = up(o + (size_t)ni * sizeof(int));
    L->off_wid = o; o = up(o + (size_t)nf * sizeof(int));
    L->off_wflat = o; o = up(o + (size_t)ni);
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

/* Names the facet in diag->field ("facet 12") and diag->index, so a tool can point at its
 * line. */
static fsp_result at_facet(int f, fsp_diag *diag, fsp_result r)
{
    if (diag)
        snprintf(diag->field, sizeof diag->field, "facet %d", f);
    return fspi_diag_index(diag, f, r);
}

/* The walk's direction map: each cell first holds a vertex whose direction from the centre
 * c, in the box scaled to a cube (ninv), falls in it, or (a cell no vertex falls in) that
 * of the nearest filled cell along its row, else along its column, else the first vertex;
 * then a facet at that vertex; then, walked to from there, the facet through which the
 * ray from c through the cell's centre leaves (when the walk can tell). */

/* The cube face of d's largest component, then a cmk x cmk grid on the face. */
int fspi_clip_cmap_cell(const fsp_clip_poly *P, const double d[3])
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
    m = 0.5 * k / m;
    i = (int)(u * m + 0.5 * k);
    j = (int)(v * m + 0.5 * k);
    i = i < 0 ? 0 : i >= k ? k - 1 : i;
    j = j < 0 ? 0 : j >= k ? k - 1 : j;
    return (face * k + i) * k + j;
}

static void fill_cmap(fsp_clip_poly *P, const int *rank)
{
    const int k = P->cmk, n = 6 * k * k;
    int v, c, any = -1, face, i, j;
    for (c = 0; c < n; c++)
        P->cmap[c] = -1;
    for (v = 0; v < P->nv; v++) {
        double d[3];
        if (P->vcorner[v] < 0)
            continue;
        d[0] = (P->vx[v] - P->c[0]) * P->ninv[0];
        d[1] = (P->vy[v] - P->c[1]) * P->ninv[1];
        d[2] = (P->vz[v] - P->c[2]) * P->ninv[2];
        c = fspi_clip_cmap_cell(P, d);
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
    for (c = 0; c < n; c++) { /* a facet at the vertex, in the walk's order ... */
        double d[3], s[3];
        int a, f;
        P->cmap[c] = rank[P->cfacet[P->vcorner[P->cmap[c]]]];
        /* ... then the one the ray from c through the cell's centre leaves by, walked to
         * from it: the start of a line that meets the scaled sphere in this cell */
        face = c / (k * k);
        i = c / k % k;
        j = c % k;
        a = face / 2;
        d[a] = face & 1 ? -1 : 1;
        d[(a + 1) % 3] = (2.0 * i + 1 - k) / k;
        d[(a + 2) % 3] = (2.0 * j + 1 - k) / k;
        for (a = 0; a < 3; a++)
            s[a] = d[a] / P->ninv[a];
        f = fspi_clip_walk_exit(P, P->c, s, P->cmap[c]);
        if (f >= 0)
            P->cmap[c] = f;
    }
}

/* Step 1: the options, the counts and the loops' sizes. */
static fsp_result check_counts(const fsp_polyhedron *poly, const fsp_clip_desc *desc,
                               fsp_diag *diag)
{
    const int nv = poly->nvertices, nf = poly->nfacets;
    int f;
    if (desc && (desc->simd < FSP_CLIP_SIMD_AUTO || desc->simd > FSP_CLIP_SIMD_AVX512))
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "simd", "simd path %d is not one of 0..3",
                             (int)desc->simd);
    if (nv > FSP_CLIP_MAX_VERTICES || nf > FSP_CLIP_MAX_FACETS)
        return fspi_diag_fail(diag, FSP_E_TOO_LARGE, 0, "polyhedron",
                             "%d vertices and %d facets exceed the limits", nv, nf);
    if (nv < 4 || nf < 4)
        return fspi_diag_fail(diag, FSP_E_NOT_CLOSED, 0, "polyhedron",
                             "%d vertices and %d facets cannot close a solid", nv, nf);
    if (poly->facet_start[0] != 0)
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "facet 0", "facet_start[0] is %d, not 0",
                             poly->facet_start[0]);
    for (f = 0; f < nf; f++) {
        int k = poly->facet_start[f + 1] - poly->facet_start[f];
        if (k < 3 || poly->facet_start[f + 1] > FSP_CLIP_MAX_INDICES)
            return at_facet(f, diag,
                            fspi_diag_fail(diag, k < 3 ? FSP_E_RANGE : FSP_E_TOO_LARGE, 0, "facet",
                                 "facet %d has %d vertices", f, k));
    }
    return FSP_OK;
}

/* Step 2: the indices in range, every coordinate and plane finite; *scale = max
 * |coordinate|. */
static fsp_result check_values(const fsp_polyhedron *poly, fsp_real *scale, fsp_diag *diag)
{
    const int nv = poly->nvertices, nf = poly->nfacets, ni = poly->facet_start[nf];
    int i;
    for (i = 0; i < ni; i++)
        if (poly->facet_vertices[i] < 0 || poly->facet_vertices[i] >= nv)
            return fspi_diag_fail(diag, FSP_E_RANGE, 0, "facet",
                                 "index %d is vertex %d, outside 0..%d", i,
                                 poly->facet_vertices[i], nv - 1);
    *scale = 0;
    for (i = 0; i < 3 * nv; i++) {
        if (!isfinite(poly->vertices[i]))
            return fspi_diag_fail(diag, FSP_E_NOT_FINITE, 0, "vertex",
                                 "vertex %d has a coordinate that is not finite", i / 3);
        if (fabs(poly->vertices[i]) > *scale)
            *scale = fabs(poly->vertices[i]);
    }
    if (poly->planes)
        for (i = 0; i < 4 * nf; i++)
            if (!isfinite(poly->planes[i]))
                return fspi_diag_fail(diag, FSP_E_NOT_FINITE, 0, "plane",
                                     "plane %d is not finite", i / 4);
    if (!(*scale > 0))
        return fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "polyhedron", "all vertices are 0");
    return FSP_OK;
}

/* Step 3: the arrays in the workspace (base aligned to 64 bytes), and the vertices and loops
 * copied in with the loops' next and previous corners. */
static fsp_clip_poly *place(const layout *L, const fsp_polyhedron *poly, char *base)
{
    const int nv = poly->nvertices, nf = poly->nfacets, ni = poly->facet_start[nf];
    fsp_clip_poly *P;
    int v, f, c;
    P = (fsp_clip_poly *)(void *)(base + L->off_poly);
    memset(P, 0, sizeof *P);
    P->nv = nv;
    P->nf = nf;
    P->ni = ni;
    P->nf4 = L->nf4;
    P->nx = (fsp_real *)(void *)(base + L->off_soa);
    P->ny = P->nx + L->nsoa;
    P->nz = P->ny + L->nsoa;
    P->nd = P->nz + L->nsoa;
    P->pl = (fsp_real *)(void *)(base + L->off_pl);
    P->vx = (fsp_real *)(void *)(base + L->off_v);
    P->vy = P->vx + nv;
    P->vz = P->vy + nv;
    P->fstart = (int *)(void *)(base + L->off_fstart);
    P->fv = (int *)(void *)(base + L->off_fv);
    P->twin = (int *)(void *)(base + L->off_twin);
    P->cfacet = (int *)(void *)(base + L->off_cfacet);
    P->vcorner = (int *)(void *)(base + L->off_vcorner);
    P->cmap = (int *)(void *)(base + L->off_cmap);
    P->cmk = L->cmk;
    P->va = (fsp_real *)(void *)(base + L->off_va);
    P->cnext = (int *)(void *)(base + L->off_next);
    P->wpl = (fsp_real *)(void *)(base + L->off_wpl);
    P->wstart = (int *)(void *)(base + L->off_wstart);
    P->wadj = (int *)(void *)(base + L->off_wadj);
    P->wid = (int *)(void *)(base + L->off_wid);
    P->wflat = (unsigned char *)(base + L->off_wflat);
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
        }
    return P;
}

/* Step 4: half-edges, each directed edge once, each with its opposite (twin), through a
 * hash table of hsize (a power of two) slots; and a corner leaving each vertex. */
static fsp_result half_edges(fsp_clip_poly *P, int *hash, int hsize, fsp_diag *diag)
{
    const int hmask = hsize - 1;
    int i, c;
    for (i = 0; i < hsize; i++)
        hash[i] = -1;
    for (c = 0; c < P->ni; c++) {
        int a = P->fv[c], b = P->fv[corner_next(P, c)];
        unsigned h = hash2(a, b, hmask);
        if (a == b)
            return at_facet(P->cfacet[c], diag,
                            fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "facet",
                                 "facet %d repeats vertex %d", P->cfacet[c], a));
        while (hash[h] >= 0) {
            int e = hash[h];
            if (P->fv[e] == a && P->fv[corner_next(P, e)] == b)
                return at_facet(P->cfacet[c], diag,
                                fspi_diag_fail(diag, FSP_E_ORIENTATION, 0, "facet",
                                     "facets %d and %d both run edge %d-%d the same way "
                                     "(inconsistent winding)",
                                     P->cfacet[e], P->cfacet[c], a, b));
            h = (h + 1) & (unsigned)hmask;
        }
        hash[h] = c;
        if (P->vcorner[a] < 0)
            P->vcorner[a] = c;
    }
    for (c = 0; c < P->ni; c++) {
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
                            fspi_diag_fail(diag, FSP_E_NOT_CLOSED, 0, "facet",
                                 "edge %d-%d of facet %d has no opposite facet", a, b,
                                 P->cfacet[c]));
    }
    return FSP_OK;
}

/* Step 5: the used vertices' box lo..hi and centroid P->g, and Euler's formula. */
static fsp_result vertex_box(fsp_clip_poly *P, fsp_real lo[3], fsp_real hi[3], fsp_diag *diag)
{
    fsp_real cen[3] = { 0, 0, 0 };
    int v, i, used = 0;
    for (v = 0; v < P->nv; v++)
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
    if (used - P->ni / 2 + P->nf != 2)
        return fspi_diag_fail(diag, FSP_E_NOT_CLOSED, 0, "polyhedron",
                             "V - E + F = %d - %d + %d is not 2: not one closed sphere", used,
                             P->ni / 2, P->nf);
    for (i = 0; i < 3; i++)
        P->g[i] = cen[i] / used;
    return FSP_OK;
}

/* Step 6: the planes, unit normals, outward, consistent with the loops (the caller's, or
 * Newell's), the padding planes after them, P->dmax; *resid gains the vertices' largest
 * distance from their facets' planes. */
static fsp_result planes(fsp_clip_poly *P, const fsp_polyhedron *poly, int nsoa, fsp_real scale,
                         fsp_real tol, fsp_real *resid, fsp_diag *diag)
{
    const fsp_real *cen = P->g;
    int f, c;
    for (f = 0; f < P->nf; f++) {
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
                            fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "facet",
                                          "facet %d has zero area", f));
        if (poly->planes) {
            const fsp_real *q = poly->planes + 4 * f;
            fsp_real ql = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
            if (!(ql > 0))
                return at_facet(f, diag, fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "plane",
                                     "plane %d has a zero normal", f));
            n[0] = q[0] / ql;
            n[1] = q[1] / ql;
            n[2] = q[2] / ql;
            d = q[3] / ql;
            if (n[0] * nw[0] + n[1] * nw[1] + n[2] * nw[2] <= 0)
                return at_facet(f, diag, fspi_diag_fail(diag, FSP_E_ORIENTATION, 0, "plane",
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
                return at_facet(f, diag, fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "facet",
                                     "vertex %d lies %.3g off the plane of facet %d", a, r, f));
            if (r > *resid)
                *resid = r;
        }
        {
            fsp_real m = n[0] * cen[0] + n[1] * cen[1] + n[2] * cen[2] - d;
            if (m >= tol)
                return at_facet(f, diag, fspi_diag_fail(diag, FSP_E_ORIENTATION, 0, "plane",
                                     "plane %d points inward (the centroid is outside it)", f));
            if (!(m < -tol))
                return at_facet(f, diag, fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "plane",
                                     "the polyhedron is flat at plane %d", f));
        }
        if (fabs(d) > P->dmax)
            P->dmax = fabs(d);
    }
    for (f = P->nf; f < nsoa; f++) { /* padding planes that never constrain */
        P->nx[f] = P->ny[f] = P->nz[f] = 0;
        P->nd[f] = 1e300;
    }
    return FSP_OK;
}

/* Step 7: local convexity: across every edge, the neighbour's vertices are inside. */
static fsp_result convexity(const fsp_clip_poly *P, fsp_real tol, fsp_real *resid, fsp_diag *diag)
{
    int c;
    for (c = 0; c < P->ni; c++) {
        int fa = P->cfacet[c], fb = P->cfacet[P->twin[c]], k;
        const fsp_real *q = P->pl + 4 * fa;
        for (k = P->fstart[fb]; k < P->fstart[fb + 1]; k++) {
            int a = P->fv[k];
            fsp_real r = q[0] * P->vx[a] + q[1] * P->vy[a] + q[2] * P->vz[a] - q[3];
            if (!(r <= tol))
                return at_facet(fa, diag, fspi_diag_fail(diag, FSP_E_NOT_CONVEX, 0, "facet",
                                     "vertex %d of facet %d lies %.3g outside facet %d", a, fb,
                                     r, fa));
            if (r > *resid)
                *resid = r;
        }
    }
    return FSP_OK;
}

/* Step 8: the bounding sphere and box, the margin delta of the vertex-based decisions, and
 * the constants of the error bounds. */
static void bounds(fsp_clip_poly *P, const fsp_real lo[3], const fsp_real hi[3], fsp_real scale,
                   fsp_real resid)
{
    int i, v;
    P->radius = 0;
    for (i = 0; i < 3; i++)
        P->c[i] = 0.5 * (lo[i] + hi[i]);
    for (v = 0; v < P->nv; v++) {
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
    for (i = 0; i < 3; i++) /* the box is not flat: the planes' check saw to that */
        P->ninv[i] = 2 / (hi[i] - lo[i]);
    P->nradius = 0;
    for (v = 0; v < P->nv; v++) {
        fsp_real dx, dy, dz;
        if (P->vcorner[v] < 0)
            continue;
        dx = (P->vx[v] - P->c[0]) * P->ninv[0];
        dy = (P->vy[v] - P->c[1]) * P->ninv[1];
        dz = (P->vz[v] - P->c[2]) * P->ninv[2];
        P->nradius = fmax(P->nradius, sqrt(dx * dx + dy * dy + dz * dz));
    }
    P->nradius *= 1 + 1e-6;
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
}

/* Whether the edge of corner c is flat: every vertex of its facet within 1000 delta of the
 * plane of the facet across it (the walk's plane tests need the distance of the point
 * where the line crosses a facet from a neighbour's plane above delta: near a flat edge
 * nearly every test would be too close to call). */
static int flat_edge(const fsp_clip_poly *P, int c)
{
    const int fa = P->cfacet[c], fb = P->cfacet[P->twin[c]];
    const fsp_real *q = P->pl + 4 * fb;
    fsp_real far = 0;
    int k;
    for (k = P->fstart[fa]; k < P->fstart[fa + 1]; k++) {
        const int a = P->fv[k];
        const fsp_real r = q[3] - (q[0] * P->vx[a] + q[1] * P->vy[a] + q[2] * P->vz[a]);
        far = r > far ? r : far;
    }
    return far < 1e3 * P->delta;
}

/* Interleaves the low 10 bits of x, y, z: a Morton code of 30 bits. */
static uint32_t morton3(uint32_t x, uint32_t y, uint32_t z)
{
    uint32_t m = 0, b;
    for (b = 0; b < 10; b++)
        m |= ((x >> b & 1u) << (3 * b)) | ((y >> b & 1u) << (3 * b + 1)) |
             ((z >> b & 1u) << (3 * b + 2));
    return m;
}

/* Sorts n keys in place (heapsort: no memory beyond the keys). */
static void sort_keys(uint64_t *a, int n)
{
    int i, end;
    for (end = n; end > 1; end--) {
        if (end == n)
            for (i = n / 2 - 1; i >= 0; i--) { /* heapify */
                int r = i, c;
                while ((c = 2 * r + 1) < n) {
                    uint64_t t;
                    if (c + 1 < n && a[c + 1] > a[c])
                        c++;
                    if (a[r] >= a[c])
                        break;
                    t = a[r]; a[r] = a[c]; a[c] = t;
                    r = c;
                }
            }
        {
            uint64_t t = a[0];
            int r = 0, c;
            a[0] = a[end - 1];
            a[end - 1] = t;
            while ((c = 2 * r + 1) < end - 1) {
                if (c + 1 < end - 1 && a[c + 1] > a[c])
                    c++;
                if (a[r] >= a[c])
                    break;
                t = a[r]; a[r] = a[c]; a[c] = t;
                r = c;
            }
        }
    }
}

/* Step 9: the walk's facets, in Morton order of their centroids in the box lo..hi, so
 * that neighbours lie near in memory: their planes (wpl), their neighbours across each
 * edge in loop order (wadj[wstart[i] .. wstart[i + 1])), all as walk indices, and the
 * caller's index of each (wid). `scratch` (the hash table, done with) holds 3 nf ints: the
 * sort keys, then rank[caller's facet] = its walk index, which fill_cmap() uses too.
 * Returns rank. */
static int *walk_facets(fsp_clip_poly *P, const fsp_real lo[3], const fsp_real hi[3],
                        int *scratch)
{
    uint64_t *key = (uint64_t *)(void *)scratch;
    int *rank = scratch + 2 * P->nf;
    int f, c, i, k = 0, nflat = 0;
    for (f = 0; f < P->nf; f++) {
        double g[3] = { 0, 0, 0 };
        uint32_t q[3];
        const int k0 = P->fstart[f], k1 = P->fstart[f + 1];
        for (c = k0; c < k1; c++) {
            g[0] += P->vx[P->fv[c]];
            g[1] += P->vy[P->fv[c]];
            g[2] += P->vz[P->fv[c]];
        }
        for (i = 0; i < 3; i++) {
            double x = hi[i] > lo[i] ? (g[i] / (k1 - k0) - lo[i]) / (hi[i] - lo[i]) : 0;
            q[i] = (uint32_t)(x <= 0 ? 0 : x >= 1 ? 1023 : x * 1023.999);
        }
        key[f] = (uint64_t)morton3(q[0], q[1], q[2]) << 32 | (uint32_t)f;
    }
    sort_keys(key, P->nf);
    for (i = 0; i < P->nf; i++) {
        f = (int)(key[i] & 0xffffffffu);
        P->wid[i] = f;
        memcpy(P->wpl + 4 * i, P->pl + 4 * f, 4 * sizeof(fsp_real));
    }
    for (i = 0; i < P->nf; i++)
        rank[P->wid[i]] = i;
    for (i = 0; i < P->nf; i++) {
        f = P->wid[i];
        P->wstart[i] = k;
        for (c = P->fstart[f]; c < P->fstart[f + 1]; c++, k++) {
            P->wadj[k] = rank[P->cfacet[P->twin[c]]];
            P->wflat[k] = (unsigned char)flat_edge(P, c);
            nflat += P->wflat[k];
        }
    }
    P->wstart[P->nf] = k;
    P->flat_many = 8 * nflat >= k;
    return rank;
}

fsp_result fsp_clip_build(fsp_clip_poly **out, const fsp_polyhedron *poly,
                          const fsp_clip_desc *desc, void *work, size_t work_size,
                          fsp_diag *diag)
{
    layout L;
    fsp_clip_poly *P;
    char *base = (char *)work;
    fsp_real scale = 0, tol, resid = 0, lo[3] = { 0, 0, 0 }, hi[3] = { 0, 0, 0 };
    fsp_result r;

    assert(out && poly && work);
    assert(poly->nvertices >= 0 && poly->nfacets >= 0 &&
           (poly->nvertices == 0 || poly->vertices));
    assert(poly->nfacets == 0 || (poly->facet_start && poly->facet_vertices));
    if ((r = check_counts(poly, desc, diag)) != FSP_OK)
        return r;
    make_layout(&L, poly->nvertices, poly->nfacets, poly->facet_start[poly->nfacets]);
    if (work_size < L.total)
        return fspi_diag_fail(diag, FSP_E_BUFFER, 0, "workspace", "%zu bytes given, %zu needed",
                             work_size, L.total);
    if ((r = check_values(poly, &scale, diag)) != FSP_OK)
        return r;
    tol = desc && desc->tolerance > 0 ? desc->tolerance : 1e-9 * scale;
    base += (64u - ((uintptr_t)base & 63u)) & 63u;
    P = place(&L, poly, base);
    if ((r = half_edges(P, (int *)(void *)(base + L.off_hash), L.hsize, diag)) != FSP_OK ||
        (r = vertex_box(P, lo, hi, diag)) != FSP_OK ||
        (r = planes(P, poly, L.nsoa, scale, tol, &resid, diag)) != FSP_OK ||
        (r = convexity(P, tol, &resid, diag)) != FSP_OK)
        return r;
    bounds(P, lo, hi, scale, resid);
    fill_cmap(P, walk_facets(P, lo, hi, (int *)(void *)(base + L.off_hash)));
    P->nf8 = (P->nf + 7) & ~7;
    {
        const fsp_clip_simd want = desc && desc->simd != FSP_CLIP_SIMD_AUTO ? desc->simd
                                                                            : FSP_CLIP_SIMD_AVX512;
        P->avx2 = want >= FSP_CLIP_SIMD_AVX2 && fsp_clip_simd_avx2();
        P->avx512 = want >= FSP_CLIP_SIMD_AVX512 && fsp_clip_simd_avx512();
    }
    *out = P;
    return FSP_OK;
}
