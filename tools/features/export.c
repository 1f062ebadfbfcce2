/* tools/features/export.c — OBJ, PLY and glTF 2.0 writers for a tessellated mask. */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "export.h"
#include "tool.h"

/* The refined surface at (u, w) with its overlays resolved once in `world` (NULL for a
 * plain mask): point x y z s t and the unit normal. */
static void surface_at(const fsp_mask *mask, const fsp_real *world, fsp_real u, fsp_real w,
                       fsp_real p[FSP_MASK_DIM], fsp_real n[3])
{
    fsp_surface s;
    fsp_real du[FSP_MASK_DIM], dw[FSP_MASK_DIM], off[6][3], len;
    int c;
    fsp_mask_surface(mask, &s);
    fsp_surface_eval(&s, u, w, p, du, dw);
    if (world) {
        fsp_refine_offset(mask, world, u, w, off);
        for (c = 0; c < 3; c++) {
            p[c] += off[0][c];
            du[c] += off[1][c];
            dw[c] += off[2][c];
        }
    }
    n[0] = du[1] * dw[2] - du[2] * dw[1];
    n[1] = du[2] * dw[0] - du[0] * dw[2];
    n[2] = du[0] * dw[1] - du[1] * dw[0];
    len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (len > 0) {
        n[0] /= len;
        n[1] /= len;
        n[2] /= len;
    } else if (!fsp_surface_normal(&s, u < 5 ? u + 1e-4 : u - 1e-4, w < 6.5 ? w + 1e-4 : w - 1e-4, n)) {
        n[0] = n[1] = 0;
        n[2] = 1;
    }
}

/* The crossing vertices, one per grid edge that a trim curve crosses: an open-addressing
 * table from the edge's vertex pair to the new vertex. */
typedef struct edge_map {
    size_t cap;
    uint64_t *key;
    uint32_t *val;
} edge_map;

static uint32_t *edge_slot(edge_map *e, uint32_t a, uint32_t b, int *fresh)
{
    uint64_t k = a < b ? ((uint64_t)a << 32 | b) : ((uint64_t)b << 32 | a);
    size_t i = (size_t)((k * 0x9e3779b97f4a7c15ull) >> 20) & (e->cap - 1);
    while (e->key[i] != UINT64_MAX && e->key[i] != k)
        i = (i + 1) & (e->cap - 1);
    *fresh = e->key[i] == UINT64_MAX;
    e->key[i] = k;
    return &e->val[i];
}

/* Grows the vertex arrays to hold `need` vertices. */
static int reserve(tool_mesh *m, int *cap, int need)
{
    float *p, *n, *t, *q;
    int c = *cap;
    if (need <= c)
        return 0;
    while (c < need)
        c *= 2;
    p = realloc(m->positions, sizeof(float) * 3 * (size_t)c);
    if (p)
        m->positions = p;
    n = realloc(m->normals, sizeof(float) * 3 * (size_t)c);
    if (n)
        m->normals = n;
    t = realloc(m->texcoords, sizeof(float) * 2 * (size_t)c);
    if (t)
        m->texcoords = t;
    q = realloc(m->params, sizeof(float) * 2 * (size_t)c);
    if (q)
        m->params = q;
    if (!p || !n || !t || !q)
        return -1;
    *cap = c;
    return 0;
}

/* Appends the surface's vertex at (u, w); its index, or -1 when memory runs out. */
static int add_vertex(tool_mesh *m, int *cap, const fsp_mask *mask, const fsp_real *world,
                      fsp_real u, fsp_real w)
{
    fsp_real pt[FSP_MASK_DIM], nr[3];
    int v = m->nverts, i;
    if (reserve(m, cap, v + 1) != 0)
        return -1;
    surface_at(mask, mask->noverlays ? world : NULL, u, w, pt, nr);
    for (i = 0; i < 3; i++) {
        m->positions[3 * v + i] = (float)pt[i];
        m->normals[3 * v + i] = (float)nr[i];
    }
    m->texcoords[2 * v] = (float)pt[3];
    m->texcoords[2 * v + 1] = (float)pt[4];
    m->params[2 * v] = (float)u;
    m->params[2 * v + 1] = (float)w;
    m->nverts++;
    return v;
}

/* The trim segment (q to q + 1) nearest to (u, w). */
static int nearest_segment(const fsp_trim *t, const float *uw)
{
    double best = 1e300;
    int q, bq = 0;
    for (q = 0; q < t->n; q++) {
        const fsp_real *a = t->uw[q], *b = t->uw[(q + 1) % t->n];
        double du = b[0] - a[0], dw = b[1] - a[1], l2 = du * du + dw * dw;
        double s = l2 > 0 ? ((uw[0] - a[0]) * du + (uw[1] - a[1]) * dw) / l2 : 0, eu, ew;
        s = s < 0 ? 0 : s > 1 ? 1 : s;
        eu = a[0] + s * du - uw[0];
        ew = a[1] + s * dw - uw[1];
        if (eu * eu + ew * ew < best) {
            best = eu * eu + ew * ew;
            bq = q;
        }
    }
    return bq;
}

static double orient(const double a[2], const double b[2], const double c[2])
{
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/* 1 when (u, w) lies strictly inside the grid triangle tri (parameters par). */
static int in_triangle(const fsp_real p[2], const float *par, const uint32_t *tri)
{
    double a[2] = { par[2 * tri[0]], par[2 * tri[0] + 1] }, b[2] = { par[2 * tri[1]], par[2 * tri[1] + 1] },
           c[2] = { par[2 * tri[2]], par[2 * tri[2] + 1] }, q[2] = { p[0], p[1] };
    double s = orient(a, b, c), d0 = orient(a, b, q) * s, d1 = orient(b, c, q) * s, d2 = orient(c, a, q) * s;
    return d0 > 0 && d1 > 0 && d2 > 0;
}

static int grow_indices(tool_mesh *m, int *icap, int more)
{
    uint32_t *p;
    int c = *icap;
    if (m->ntris + more <= c)
        return 0;
    while (c < m->ntris + more)
        c *= 2;
    if (!(p = realloc(m->indices, sizeof(uint32_t) * 3 * (size_t)c)))
        return -1;
    m->indices = p;
    *icap = c;
    return 0;
}

/* Longest polygon a cut can make: the triangle's corners, and per trim its vertices, two
 * crossings per segment (a segment meets a triangle's boundary at most twice) and a bridge. */
#define CUT_POLY_MAX (3 + FSP_TRIM_MAX * (3 * FSP_TRIM_MAX_POINTS + 4))

/* Triangulates the simple polygon poly[0..n) (in the winding of the grid's triangles, in
 * (u, w)) by ear clipping; a fan where no ear is found (a degenerate polygon). */
static int emit_polygon(tool_mesh *m, int *icap, const uint32_t *poly, int n)
{
    uint32_t v[CUT_POLY_MAX];
    double area = 0;
    int i, left = n;
    if (grow_indices(m, icap, n - 2) != 0)
        return -1;
    memcpy(v, poly, sizeof(uint32_t) * (size_t)n);
    for (i = 0; i < n; i++) {
        const float *a = m->params + 2 * v[i], *b = m->params + 2 * v[(i + 1) % n];
        area += (double)a[0] * b[1] - (double)b[0] * a[1];
    }
    while (left > 3) {
        int found = 0;
        for (i = 0; i < left && !found; i++) {
            int ia = (i + left - 1) % left, ib = i, ic = (i + 1) % left, j;
            double pa[2] = { m->params[2 * v[ia]], m->params[2 * v[ia] + 1] };
            double pb[2] = { m->params[2 * v[ib]], m->params[2 * v[ib] + 1] };
            double pc[2] = { m->params[2 * v[ic]], m->params[2 * v[ic] + 1] };
            double o = orient(pa, pb, pc);
            if (!(o * area > 0))
                continue; /* a reflex or flat corner */
            for (j = 0; j < left; j++) {
                double q[2] = { m->params[2 * v[j]], m->params[2 * v[j] + 1] };
                /* a bridge repeats vertices: a repeat of a corner is no obstacle */
                if (j == ia || j == ib || j == ic || v[j] == v[ia] || v[j] == v[ib] || v[j] == v[ic])
                    continue;
                if (orient(pa, pb, q) * area >= 0 && orient(pb, pc, q) * area >= 0 &&
                    orient(pc, pa, q) * area >= 0)
                    break;
            }
            if (j < left)
                continue;
            m->indices[3 * m->ntris] = v[ia];
            m->indices[3 * m->ntris + 1] = v[ib];
            m->indices[3 * m->ntris + 2] = v[ic];
            m->ntris++;
            memmove(v + ib, v + ib + 1, sizeof(uint32_t) * (size_t)(left - ib - 1));
            left--;
            found = 1;
        }
        if (!found)
            break;
    }
    for (i = 1; i + 1 < left; i++) {
        m->indices[3 * m->ntris] = v[0];
        m->indices[3 * m->ntris + 1] = v[i];
        m->indices[3 * m->ntris + 2] = v[i + 1];
        m->ntris++;
    }
    return 0;
}

/* ---- a grid triangle minus the trim polygons (Weiler-Atherton on one triangle) ---- */

#define CUT_XING_MAX (2 * FSP_TRIM_MAX * FSP_TRIM_MAX_POINTS)

/* Where a trim segment crosses the triangle's boundary. */
typedef struct xing {
    double key;      /* along the boundary, corner k at k: edge k + lambda */
    double pk;       /* along the trim: segment j + mu */
    int trim, enter; /* enter: the boundary, walked counter-clockwise, goes into the trim */
    int used;
    uint32_t v;      /* the crossing's vertex */
    double uw[2];
} xing;

/* The crossing vertices, one per (grid edge, trim segment) that cross, shared by the two
 * triangles of the edge: an open-addressing table that grows. */
typedef struct xmap {
    size_t cap, n;
    uint64_t *edge;
    uint32_t *seg, *val;
} xmap;

static size_t xmap_find(const xmap *x, uint64_t edge, uint32_t seg)
{
    size_t i = (size_t)(((edge ^ (uint64_t)seg * 0xff51afd7ed558ccdull) * 0x9e3779b97f4a7c15ull) >> 20) &
               (x->cap - 1);
    while (x->edge[i] != UINT64_MAX && (x->edge[i] != edge || x->seg[i] != seg))
        i = (i + 1) & (x->cap - 1);
    return i;
}

static int xmap_grow(xmap *x)
{
    xmap g;
    size_t i;
    g.cap = x->cap ? 2 * x->cap : 1024;
    g.n = x->n;
    g.edge = malloc(sizeof(uint64_t) * g.cap);
    g.seg = malloc(sizeof(uint32_t) * g.cap);
    g.val = malloc(sizeof(uint32_t) * g.cap);
    if (!g.edge || !g.seg || !g.val) {
        free(g.edge);
        free(g.seg);
        free(g.val);
        return -1;
    }
    memset(g.edge, 0xff, sizeof(uint64_t) * g.cap);
    for (i = 0; i < x->cap; i++)
        if (x->edge[i] != UINT64_MAX) {
            size_t j = xmap_find(&g, x->edge[i], x->seg[i]);
            g.edge[j] = x->edge[i];
            g.seg[j] = x->seg[i];
            g.val[j] = x->val[i];
        }
    free(x->edge);
    free(x->seg);
    free(x->val);
    *x = g;
    return 0;
}

static double orient2(const double a[2], const double b[2], double cu, double cw)
{
    return (b[0] - a[0]) * (cw - a[1]) - (b[1] - a[1]) * (cu - a[0]);
}

/* 1 when segments p-q and r-s cross at a point inside both. */
static int segments_cross(const double p[2], const double q[2], const double r[2], const double s[2])
{
    double d1 = orient2(p, q, r[0], r[1]), d2 = orient2(p, q, s[0], s[1]);
    double d3 = orient2(r, s, p[0], p[1]), d4 = orient2(r, s, q[0], q[1]);
    return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

static int point_in_poly(double (*p)[2], int n, double u, double w)
{
    int i, j, in = 0;
    for (i = 0, j = n - 1; i < n; j = i++)
        if ((p[i][1] > w) != (p[j][1] > w) &&
            u < (p[j][0] - p[i][0]) * (w - p[i][1]) / (p[j][1] - p[i][1]) + p[i][0])
            in = !in;
    return in;
}

typedef struct cutter {
    tool_mesh *m;
    int *cap, *icap;
    const fsp_mask *mask;
    const fsp_real *world;
    xmap map;
    xing x[CUT_XING_MAX];
    int order[CUT_XING_MAX];
    uint32_t poly[CUT_POLY_MAX];
    double puw[CUT_POLY_MAX][2];
    int start[CUT_POLY_MAX / 3 + 1], len[CUT_POLY_MAX / 3 + 1];
    double bbox[FSP_TRIM_MAX][4];
    int sigma[FSP_TRIM_MAX];
} cutter;

/* 1 when the trims' bounding boxes miss the triangle: it is kept whole. */
static int cut_misses(const cutter *c, double t[3][2])
{
    int k;
    double lo[2], hi[2];
    lo[0] = fmin(t[0][0], fmin(t[1][0], t[2][0]));
    hi[0] = fmax(t[0][0], fmax(t[1][0], t[2][0]));
    lo[1] = fmin(t[0][1], fmin(t[1][1], t[2][1]));
    hi[1] = fmax(t[0][1], fmax(t[1][1], t[2][1]));
    for (k = 0; k < c->mask->ntrims; k++)
        if (!(hi[0] < c->bbox[k][0] || lo[0] > c->bbox[k][2] || hi[1] < c->bbox[k][1] || lo[1] > c->bbox[k][3]))
            return 0;
    return 1;
}

/* Appends vertex id v at (u, w) to the polygon being built (np), skipping a repeat. */
static int cut_push(cutter *c, int *np, int first, uint32_t v, double u, double w)
{
    if (*np >= CUT_POLY_MAX)
        return -1;
    if (*np > first && c->poly[*np - 1] == v)
        return 0;
    c->poly[*np] = v;
    c->puw[*np][0] = u;
    c->puw[*np][1] = w;
    (*np)++;
    return 0;
}

static int cmp_key(const xing *p, const xing *q, int tie)
{
    if (p->key != q->key)
        return p->key < q->key ? -1 : 1;
    if (p->trim != q->trim)
        return p->trim < q->trim ? -1 : 1;
    return (p->pk < q->pk ? -1 : p->pk > q->pk) * (tie ? -1 : 1);
}

static void sort_by_key(int *o, int n, const xing *x, int tie)
{
    int i, j;
    for (i = 1; i < n; i++) /* insertion sort: a handful of crossings */
        for (j = i; j > 0 && cmp_key(&x[o[j - 1]], &x[o[j]], tie) > 0; j--) {
            int t = o[j];
            o[j] = o[j - 1];
            o[j - 1] = t;
        }
}

/* The next crossing of trim k after crossing y along the trim, walked in direction d
 * (+1 forward, -1 backward), or -1. */
static int next_on_trim(const cutter *c, int nx, int y, int d)
{
    int i, best = -1, wrap = -1;
    for (i = 0; i < nx; i++) {
        if (i == y || c->x[i].trim != c->x[y].trim)
            continue;
        if (d > 0) {
            if (c->x[i].pk > c->x[y].pk && (best < 0 || c->x[i].pk < c->x[best].pk))
                best = i;
            if (wrap < 0 || c->x[i].pk < c->x[wrap].pk)
                wrap = i;
        } else {
            if (c->x[i].pk < c->x[y].pk && (best < 0 || c->x[i].pk > c->x[best].pk))
                best = i;
            if (wrap < 0 || c->x[i].pk > c->x[wrap].pk)
                wrap = i;
        }
    }
    return best >= 0 ? best : wrap;
}

/* Appends the trim's vertices strictly between positions a and b along it (direction d),
 * leaving out one within 1e-9 of either end (it would make an edge of no length). 0, 1
 * when the polygon is full, -1 when memory runs out. */
static int cut_trim_run(cutter *c, int *np, int first, int k, double a, double b, int d,
                        const double ea[2], const double eb[2])
{
    const fsp_trim *tr = &c->mask->trims[k];
    int n = tr->n, i, step = d > 0 ? 1 : -1;
    if (d > 0) {
        if (b <= a)
            b += n;
        i = (int)floor(a) + 1;
    } else {
        if (b >= a)
            b -= n;
        i = (int)ceil(a) - 1;
    }
    for (; d > 0 ? i < b : i > b; i += step) {
        const fsp_real *q = tr->uw[((i % n) + n) % n];
        int v;
        if (hypot(q[0] - ea[0], q[1] - ea[1]) < 1e-9 || hypot(q[0] - eb[0], q[1] - eb[1]) < 1e-9)
            continue;
        if ((v = add_vertex(c->m, c->cap, c->mask, c->world, q[0], q[1])) < 0)
            return -1;
        if (cut_push(c, np, first, (uint32_t)v, q[0], q[1]) != 0)
            return 1;
    }
    return 0;
}

/* The outlines of the part of triangle (tv, t) outside the trims, from the crossings
 * c->x[0..nx): from each crossing where the boundary leaves a trim, along the boundary to
 * where it enters one, then back along that trim's curve (its inside on the right) to
 * where it leaves the triangle. Crossings at one point are taken in the order of their
 * place along the trim, ascending (tie 0) or descending (tie 1). Returns 0, 1 when the
 * crossings do not close into outlines, or -1 (out of memory). */
static int cut_walk(cutter *c, int nx, const uint32_t tv[3], double t[3][2], int tie, int *np, int *npoly)
{
    int i;
    *np = *npoly = 0;
    for (i = 0; i < nx; i++) {
        c->order[i] = i;
        c->x[i].used = 0;
    }
    sort_by_key(c->order, nx, c->x, tie);
    for (i = 0; i < nx; i++) {
        int s = c->order[i], cur = s, pos = i, guard = 0;
        if (c->x[s].used || c->x[s].enter)
            continue;
        c->start[*npoly] = *np;
        c->x[s].used = 1;
        for (;;) {
            int y, z, d, cc;
            double ky;
            if (cut_push(c, np, c->start[*npoly], c->x[cur].v, c->x[cur].uw[0], c->x[cur].uw[1]) != 0 ||
                ++guard > nx)
                return 1;
            y = c->order[(pos + 1) % nx];
            ky = c->x[y].key <= c->x[cur].key ? c->x[y].key + 3 : c->x[y].key;
            for (cc = (int)floor(c->x[cur].key) + 1; cc < ky; cc++)
                if (cut_push(c, np, c->start[*npoly], tv[cc % 3], t[cc % 3][0], t[cc % 3][1]) != 0)
                    return 1;
            if (!c->x[y].enter || c->x[y].used)
                return 1;
            c->x[y].used = 1;
            if (cut_push(c, np, c->start[*npoly], c->x[y].v, c->x[y].uw[0], c->x[y].uw[1]) != 0)
                return 1;
            d = -c->sigma[c->x[y].trim];
            if ((z = next_on_trim(c, nx, y, d)) < 0 || c->x[z].enter)
                return 1;
            if ((cc = cut_trim_run(c, np, c->start[*npoly], c->x[y].trim, c->x[y].pk, c->x[z].pk, d,
                                   c->x[y].uw, c->x[z].uw)) != 0)
                return cc;
            if (z == s)
                break;
            if (c->x[z].used)
                return 1;
            c->x[z].used = 1;
            cur = z;
            for (pos = 0; c->order[pos] != z; pos++)
                ;
        }
        if (*np - c->start[*npoly] > 1 && c->poly[*np - 1] == c->poly[c->start[*npoly]])
            (*np)--;
        c->len[*npoly] = *np - c->start[*npoly];
        if (c->len[*npoly] >= 3)
            (*npoly)++;
        else
            *np = c->start[*npoly];
    }
    for (i = 0; i < nx; i++)
        if (!c->x[i].used)
            return 1;
    return 0;
}

/* Cuts grid triangle tri (vertex ids, in the grid's winding) by the trims and appends the
 * part outside them. Returns 0, 1 when the cut met a case it does not handle (two
 * crossings at one point: the caller cuts the simple way), or -1 (out of memory). */
static int cut_triangle(cutter *c, const uint32_t *tri)
{
    const float *par = c->m->params;
    uint32_t tv[3];
    double t[3][2];
    int nx = 0, k, e, j, i, np = 0, npoly = 0, flip, holes[FSP_TRIM_MAX], nholes = 0, drop = 0;
    int count[FSP_TRIM_MAX];
    for (e = 0; e < 3; e++) {
        tv[e] = tri[e];
        t[e][0] = par[2 * tri[e]];
        t[e][1] = par[2 * tri[e] + 1];
    }
    if (cut_misses(c, t))
        return emit_polygon(c->m, c->icap, tri, 3);
    /* counter-clockwise in (u, w) */
    flip = orient2(t[0], t[1], t[2][0], t[2][1]) < 0;
    if (flip) {
        double s0 = t[1][0], s1 = t[1][1];
        uint32_t sv = tv[1];
        t[1][0] = t[2][0];
        t[1][1] = t[2][1];
        t[2][0] = s0;
        t[2][1] = s1;
        tv[1] = tv[2];
        tv[2] = sv;
    }
    for (k = 0; k < c->mask->ntrims; k++) {
        const fsp_trim *tr = &c->mask->trims[k];
        count[k] = 0;
        for (e = 0; e < 3; e++) {
            /* the edge in a fixed order (lower vertex id first), so that the triangles on
             * both sides of it find the same crossings at the same points */
            int ea = e, eb = (e + 1) % 3, lo = tv[ea] < tv[eb] ? ea : eb, hi = lo == ea ? eb : ea;
            const double *A = t[lo], *B = t[hi];
            for (j = 0; j < tr->n; j++) {
                double P[2] = { tr->uw[j][0], tr->uw[j][1] };
                double Q[2] = { tr->uw[(j + 1) % tr->n][0], tr->uw[(j + 1) % tr->n][1] };
                double oa = orient2(P, Q, A[0], A[1]), ob = orient2(P, Q, B[0], B[1]);
                double op = orient2(A, B, P[0], P[1]), oq = orient2(A, B, Q[0], Q[1]), lam, os;
                uint64_t key;
                size_t slot;
                xing *x;
                /* a point on a line counts as on its right: crossings agree with sides */
                if ((oa > 0) == (ob > 0) || (op > 0) == (oq > 0))
                    continue;
                if (nx >= CUT_XING_MAX)
                    return 1;
                x = &c->x[nx++];
                lam = oa / (oa - ob);
                x->trim = k;
                x->pk = j + op / (op - oq);
                if (x->pk >= j + 1)
                    x->pk = nextafter((double)(j + 1), 0.0);
                x->used = 0;
                os = lo == ea ? oa : ob;
                /* the trim's inside is on its left when it runs counter-clockwise */
                x->enter = (os > 0) == (c->sigma[k] < 0);
                x->key = e + (lo == ea ? lam : 1 - lam);
                x->uw[0] = A[0] + lam * (B[0] - A[0]);
                x->uw[1] = A[1] + lam * (B[1] - A[1]);
                key = (uint64_t)tv[lo] << 32 | tv[hi];
                if (2 * (c->map.n + 1) > c->map.cap && xmap_grow(&c->map) != 0)
                    return -1;
                slot = xmap_find(&c->map, key, (uint32_t)(k * FSP_TRIM_MAX_POINTS + j));
                if (c->map.edge[slot] == UINT64_MAX) {
                    int v;
                    if (lam < 1e-9)
                        v = (int)tv[lo];
                    else if (lam > 1 - 1e-9)
                        v = (int)tv[hi];
                    else if ((v = add_vertex(c->m, c->cap, c->mask, c->world, x->uw[0], x->uw[1])) < 0)
                        return -1;
                    c->map.edge[slot] = key;
                    c->map.seg[slot] = (uint32_t)(k * FSP_TRIM_MAX_POINTS + j);
                    c->map.val[slot] = (uint32_t)v;
                    c->map.n++;
                }
                x->v = c->map.val[slot];
                count[k]++;
            }
        }
        if (count[k] % 2)
            return 1;
        if (count[k] == 0) {
            double c0[2] = { tr->uw[0][0], tr->uw[0][1] };
            if (orient2(t[0], t[1], c0[0], c0[1]) > 0 && orient2(t[1], t[2], c0[0], c0[1]) > 0 &&
                orient2(t[2], t[0], c0[0], c0[1]) > 0)
                holes[nholes++] = k; /* the whole trim inside the triangle */
            else if (fsp_mask_trim_at(c->mask, t[0][0], t[0][1]) == k)
                drop = 1; /* the triangle inside the trim */
        }
    }
    if (drop && nx == 0)
        return 0;
    /* the outlines: from each crossing where the boundary leaves a trim, along the
     * boundary to where it enters one, then back along that trim's curve (its inside
     * on the right) to where it leaves the triangle; two crossings at one point (a trim
     * vertex on an edge, the trim turning back there) close one way or the other */
    if ((i = cut_walk(c, nx, tv, t, 0, &np, &npoly)) == 1)
        i = cut_walk(c, nx, tv, t, 1, &np, &npoly);
    if (i != 0)
        return i;
    if (nx == 0) {
        c->start[0] = 0;
        for (e = 0; e < 3; e++)
            cut_push(c, &np, 0, tv[e], t[e][0], t[e][1]);
        c->len[0] = 3;
        npoly = 1;
    }
    /* a trim inside the triangle: a hole, joined to the polygon around it by a bridge
     * (a vertex pair whose segment crosses no edge), walked with its inside on the right */
    for (j = 0; j < nholes; j++) {
        const fsp_trim *tr = &c->mask->trims[holes[j]];
        int p, bo = -1, bh = -1, o, h, d = -c->sigma[holes[j]], q, first;
        double best = 1e300;
        for (p = 0; p < npoly; p++)
            if (point_in_poly(c->puw + c->start[p], c->len[p], tr->uw[0][0], tr->uw[0][1]))
                break;
        if (p == npoly || np + tr->n + 2 > CUT_POLY_MAX)
            return 1;
        for (o = 0; o < c->len[p]; o++)
            for (h = 0; h < tr->n; h++) {
                const double *po = c->puw[c->start[p] + o];
                double ph[2] = { tr->uw[h][0], tr->uw[h][1] }, l = hypot(po[0] - ph[0], po[1] - ph[1]);
                int ok = l < best, a, b2, hh;
                for (a = 0; ok && a < c->len[p]; a++) {
                    b2 = (a + 1) % c->len[p];
                    if (a != o && b2 != o)
                        ok = !segments_cross(po, ph, c->puw[c->start[p] + a], c->puw[c->start[p] + b2]);
                }
                for (hh = 0; ok && hh < nholes; hh++) {
                    const fsp_trim *th = &c->mask->trims[holes[hh]];
                    for (a = 0; ok && a < th->n; a++) {
                        double ra[2] = { th->uw[a][0], th->uw[a][1] };
                        double rb[2] = { th->uw[(a + 1) % th->n][0], th->uw[(a + 1) % th->n][1] };
                        b2 = (a + 1) % th->n;
                        if (hh != j || (a != h && b2 != h))
                            ok = !segments_cross(po, ph, ra, rb);
                    }
                }
                if (ok) {
                    best = l;
                    bo = o;
                    bh = h;
                }
            }
        if (bo < 0)
            return 1;
        /* open room after the bridge vertex and splice the hole in: o, h ... h, o */
        first = c->start[p] + bo + 1;
        memmove(c->poly + first + tr->n + 2, c->poly + first, sizeof(uint32_t) * (size_t)(np - first));
        memmove(c->puw + first + tr->n + 2, c->puw + first, sizeof(double) * 2 * (size_t)(np - first));
        for (q = 0; q <= tr->n; q++) {
            int hv = ((bh + d * q) % tr->n + tr->n) % tr->n, v;
            if (q == tr->n)
                v = (int)c->poly[first];
            else if ((v = add_vertex(c->m, c->cap, c->mask, c->world, tr->uw[hv][0], tr->uw[hv][1])) < 0)
                return -1;
            c->poly[first + q] = (uint32_t)v;
            c->puw[first + q][0] = tr->uw[hv][0];
            c->puw[first + q][1] = tr->uw[hv][1];
        }
        c->poly[first + tr->n + 1] = c->poly[first - 1];
        c->puw[first + tr->n + 1][0] = c->puw[first - 1][0];
        c->puw[first + tr->n + 1][1] = c->puw[first - 1][1];
        np += tr->n + 2;
        c->len[p] += tr->n + 2;
        for (q = p + 1; q < npoly; q++)
            c->start[q] += tr->n + 2;
    }
    for (i = 0; i < npoly; i++) {
        uint32_t *pl = c->poly + c->start[i];
        if (flip) /* back to the grid's winding */
            for (j = 0; j < c->len[i] / 2; j++) {
                uint32_t s = pl[j];
                pl[j] = pl[c->len[i] - 1 - j];
                pl[c->len[i] - 1 - j] = s;
            }
        if (emit_polygon(c->m, c->icap, pl, c->len[i]) != 0)
            return -1;
    }
    return 0;
}

/* ---- finer where the overlays are ---- */

/* A refined mask's grid, finer over its overlays: a cell whose centre lies in an overlay's
 * rectangle is split in four (vertices at half the grid's spacing, on the lattice of
 * (2 nu - 1) x (2 nw - 1) points), a cell beside such a cell is fanned from its centre to
 * the midpoints of the edges it shares with them, so that no vertex lies on another
 * triangle's edge. The grid's vertices keep their indices; the new ones follow them.
 * *tri_idx gets the triangles (malloc'ed), in the winding of fsp_mask_tessellate's. Returns
 * the number of triangles, or -1 when memory runs out. */
static int dense_triangles(tool_mesh *m, int *cap, const fsp_mask *mask, const fsp_real *world,
                           uint32_t **tri_idx)
{
    int nu = m->nu, nw = m->nw, fu = 2 * nu - 1, fw = 2 * nw - 1, i, j, k, o, tris = 0;
    int *fine = malloc(sizeof(int) * (size_t)fu * (size_t)fw);
    unsigned char *fin = malloc((size_t)(nu - 1) * (size_t)(nw - 1));
    uint32_t *idx = malloc(sizeof(uint32_t) * 3 * 8 * (size_t)(nu - 1) * (size_t)(nw - 1));
    if (!fine || !fin || !idx)
        goto oom;
    for (k = 0; k < fu * fw; k++)
        fine[k] = -1;
    for (i = 0; i < nu; i++)
        for (j = 0; j < nw; j++)
            fine[2 * i * fw + 2 * j] = i * nw + j;
    for (i = 0; i + 1 < nu; i++)
        for (j = 0; j + 1 < nw; j++) {
            fsp_real uc = FSP_MASK_UMAX * ((fsp_real)i + 0.5) / (fsp_real)(nu - 1);
            fsp_real wc = FSP_MASK_WMAX * ((fsp_real)j + 0.5) / (fsp_real)(nw - 1);
            fin[i * (nw - 1) + j] = 0;
            for (o = 0; o < mask->noverlays; o++)
                if (uc > mask->overlays[o].u0 && uc < mask->overlays[o].u1 && wc > mask->overlays[o].w0 &&
                    wc < mask->overlays[o].w1)
                    fin[i * (nw - 1) + j] = 1;
        }
#define FINE(I, J) (fine[(I) * fw + (J)] >= 0 ? fine[(I) * fw + (J)] : \
                    (fine[(I) * fw + (J)] = add_vertex(m, cap, mask, world, \
                        FSP_MASK_UMAX * (fsp_real)(I) / (fsp_real)(fu - 1), FSP_MASK_WMAX * (fsp_real)(J) / (fsp_real)(fw - 1))))
    for (i = 0; i + 1 < nu; i++)
        for (j = 0; j + 1 < nw; j++) {
            int I = 2 * i, J = 2 * j;
            if (fin[i * (nw - 1) + j]) {
                int di, dj;
                for (di = 0; di < 2; di++)
                    for (dj = 0; dj < 2; dj++) {
                        int a = FINE(I + di, J + dj), b = FINE(I + di + 1, J + dj), c = FINE(I + di, J + dj + 1),
                            d = FINE(I + di + 1, J + dj + 1);
                        if (a < 0 || b < 0 || c < 0 || d < 0)
                            goto oom;
                        idx[3 * tris] = (uint32_t)a;
                        idx[3 * tris + 1] = (uint32_t)b;
                        idx[3 * tris + 2] = (uint32_t)c;
                        idx[3 * tris + 3] = (uint32_t)b;
                        idx[3 * tris + 4] = (uint32_t)d;
                        idx[3 * tris + 5] = (uint32_t)c;
                        tris += 2;
                    }
            } else {
                /* the edges shared with split cells: w = j (below), u = i + 1, w = j + 1, u = i */
                int split[4], ring[8][2], n = 0, q, ctr;
                split[0] = j > 0 && fin[i * (nw - 1) + j - 1];
                split[1] = i + 2 < nu && fin[(i + 1) * (nw - 1) + j];
                split[2] = j + 2 < nw && fin[i * (nw - 1) + j + 1];
                split[3] = i > 0 && fin[(i - 1) * (nw - 1) + j];
                if (!split[0] && !split[1] && !split[2] && !split[3]) {
                    uint32_t a = (uint32_t)(i * nw + j), b = a + (uint32_t)nw, c = a + 1, d = b + 1;
                    idx[3 * tris] = a;
                    idx[3 * tris + 1] = b;
                    idx[3 * tris + 2] = c;
                    idx[3 * tris + 3] = b;
                    idx[3 * tris + 4] = d;
                    idx[3 * tris + 5] = c;
                    tris += 2;
                    continue;
                }
                /* counter-clockwise in (i, j), as the grid's (a, b, c) */
                ring[n][0] = I, ring[n++][1] = J;
                if (split[0])
                    ring[n][0] = I + 1, ring[n++][1] = J;
                ring[n][0] = I + 2, ring[n++][1] = J;
                if (split[1])
                    ring[n][0] = I + 2, ring[n++][1] = J + 1;
                ring[n][0] = I + 2, ring[n++][1] = J + 2;
                if (split[2])
                    ring[n][0] = I + 1, ring[n++][1] = J + 2;
                ring[n][0] = I, ring[n++][1] = J + 2;
                if (split[3])
                    ring[n][0] = I, ring[n++][1] = J + 1;
                if ((ctr = FINE(I + 1, J + 1)) < 0)
                    goto oom;
                for (q = 0; q < n; q++) {
                    int a = FINE(ring[q][0], ring[q][1]), b = FINE(ring[(q + 1) % n][0], ring[(q + 1) % n][1]);
                    if (a < 0 || b < 0)
                        goto oom;
                    idx[3 * tris] = (uint32_t)ctr;
                    idx[3 * tris + 1] = (uint32_t)a;
                    idx[3 * tris + 2] = (uint32_t)b;
                    tris++;
                }
            }
        }
#undef FINE
    free(fine);
    free(fin);
    *tri_idx = idx;
    return tris;
oom:
    free(fine);
    free(fin);
    free(idx);
    return -1;
}

int tool_mesh_build_trims(tool_mesh *m, const fsp_mask *mask, int nu, int nw, int trims)
{
    static fsp_real world[3 * FSP_REFINE_MAX_CPS];
    fsp_tess t;
    edge_map em = { 0, NULL, NULL };
    cutter *cut = NULL;
    unsigned char *inside = NULL;
    uint32_t *grid_idx = NULL;
    int nv, ni, tris, cap, icap, icap0, k, i;
    memset(m, 0, sizeof *m);
    if (nu == 0)
        nu = FSP_TESS_DEFAULT_NU;
    if (nw == 0)
        nw = FSP_TESS_DEFAULT_NW;
    if (nu < 2 || nu > FSP_TESS_MAX || nw < 2 || nw > FSP_TESS_MAX) {
        tool_error("resolution %d x %d is outside 2..%d", nu, nw, FSP_TESS_MAX);
        return -1;
    }
    nv = fsp_tess_vertex_count(nu, nw);
    ni = fsp_tess_index_count(nu, nw);
    cap = nv;
    m->positions = malloc(sizeof(float) * 3 * (size_t)nv);
    m->normals = malloc(sizeof(float) * 3 * (size_t)nv);
    m->texcoords = malloc(sizeof(float) * 2 * (size_t)nv);
    m->params = malloc(sizeof(float) * 2 * (size_t)nv);
    /* a cut triangle gives at most two: twice the grid's triangles at most */
    m->indices = malloc(sizeof(uint32_t) * 2 * (size_t)ni);
    grid_idx = malloc(sizeof(uint32_t) * (size_t)ni);
    inside = malloc((size_t)nv);
    if (!m->positions || !m->normals || !m->texcoords || !m->params || !m->indices || !grid_idx ||
        !inside)
        goto oom;
    icap0 = 2 * ni / 3;
    memset(&t, 0, sizeof t);
    t.nu = nu;
    t.nw = nw;
    t.positions = m->positions;
    t.normals = m->normals;
    t.texcoords = m->texcoords;
    t.params = m->params;
    t.indices = grid_idx;
    tris = fsp_mask_tessellate(mask, &t);
    if (tris < 0) {
        tool_error("tessellation failed");
        goto fail;
    }
    m->nu = nu;
    m->nw = nw;
    m->nverts = nv;
    if (mask->noverlays) {
        uint32_t *fine_idx = NULL;
        unsigned char *in2;
        fsp_refine_resolve(mask, world);
        if ((tris = dense_triangles(m, &cap, mask, world, &fine_idx)) < 0)
            goto oom;
        free(grid_idx);
        grid_idx = fine_idx;
        ni = 3 * tris;
        nv = m->nverts;
        if (!(in2 = realloc(inside, (size_t)nv)))
            goto oom;
        inside = in2;
        if (grow_indices(m, &icap0, tris) != 0)
            goto oom;
    }
    if (!trims || mask->ntrims == 0) {
        memcpy(m->indices, grid_idx, sizeof(uint32_t) * 3 * (size_t)tris);
        m->ntris = tris;
        free(grid_idx);
        free(inside);
        return 0;
    }
    for (i = 0; i < nv; i++)
        inside[i] = fsp_mask_trim_at(mask, m->params[2 * i], m->params[2 * i + 1]) >= 0;
    {   /* room for twice the crossings there can be: two per triangle a curve crosses */
        size_t mixed = 0;
        for (k = 0; k < tris; k++) {
            int nin = inside[grid_idx[3 * k]] + inside[grid_idx[3 * k + 1]] + inside[grid_idx[3 * k + 2]];
            mixed += nin == 1 || nin == 2;
        }
        em.cap = 64;
        while (em.cap < 4 * mixed)
            em.cap *= 2;
    }
    em.key = malloc(sizeof(uint64_t) * em.cap);
    em.val = malloc(sizeof(uint32_t) * em.cap);
    if (!em.key || !em.val)
        goto oom;
    memset(em.key, 0xff, sizeof(uint64_t) * em.cap);
    m->ntris = 0;
    icap = icap0; /* triangles the indices hold */
    if (!(cut = calloc(1, sizeof *cut)))
        goto oom;
    cut->m = m;
    cut->cap = &cap;
    cut->icap = &icap;
    cut->mask = mask;
    cut->world = world;
    if (xmap_grow(&cut->map) != 0)
        goto oom;
    for (k = 0; k < mask->ntrims; k++) {
        const fsp_trim *tr = &mask->trims[k];
        double area = 0;
        int q;
        cut->bbox[k][0] = cut->bbox[k][1] = 1e300;
        cut->bbox[k][2] = cut->bbox[k][3] = -1e300;
        for (q = 0; q < tr->n; q++) {
            const fsp_real *a = tr->uw[q], *b = tr->uw[(q + 1) % tr->n];
            area += a[0] * b[1] - b[0] * a[1];
            cut->bbox[k][0] = fmin(cut->bbox[k][0], a[0]);
            cut->bbox[k][1] = fmin(cut->bbox[k][1], a[1]);
            cut->bbox[k][2] = fmax(cut->bbox[k][2], a[0]);
            cut->bbox[k][3] = fmax(cut->bbox[k][3], a[1]);
        }
        cut->sigma[k] = area >= 0 ? 1 : -1;
    }
    for (k = 0; k < tris; k++) {
        const uint32_t *tri = grid_idx + 3 * k;
        uint32_t poly[3 + 2 + 2 * FSP_TRIM_MAX_POINTS];
        int np = 0, nin = inside[tri[0]] + inside[tri[1]] + inside[tri[2]], e, enter = -1, exit_ = -1;
        int trim = -1, simple = 1, rc = cut_triangle(cut, tri);
        if (rc < 0)
            goto oom;
        if (rc == 0)
            continue;
        /* a case the cut does not handle: triangles whole or cut at one crossing per edge */
        m->fallbacks++;
        if (nin == 3)
            continue;
        if (nin == 0) {
            if (grow_indices(m, &icap, 1) != 0)
                goto oom;
            memcpy(m->indices + 3 * m->ntris++, tri, sizeof(uint32_t) * 3);
            continue;
        }
        for (e = 0; e < 3; e++)
            if (inside[tri[e]]) {
                int tt = fsp_mask_trim_at(mask, m->params[2 * tri[e]], m->params[2 * tri[e] + 1]);
                simple = simple && (trim < 0 || tt == trim);
                trim = tt;
            }
        for (e = 0; e < 3; e++) {
            uint32_t a = tri[e], b = tri[(e + 1) % 3];
            if (!inside[a])
                poly[np++] = a;
            if (inside[a] != inside[b]) {
                int fresh;
                uint32_t *slot = edge_slot(&em, a, b, &fresh);
                if (fresh) {
                    /* bisection along the edge from its outside end o to its inside end n */
                    uint32_t o = inside[a] ? b : a, n = inside[a] ? a : b;
                    fsp_real uo = m->params[2 * o], wo = m->params[2 * o + 1];
                    fsp_real un = m->params[2 * n], wn = m->params[2 * n + 1];
                    fsp_real lo = 0, hi = 1;
                    int it, v;
                    for (it = 0; it < 32; it++) {
                        fsp_real mid = 0.5 * (lo + hi);
                        if (fsp_mask_trim_at(mask, uo + mid * (un - uo), wo + mid * (wn - wo)) >= 0)
                            hi = mid;
                        else
                            lo = mid;
                    }
                    if ((v = add_vertex(m, &cap, mask, world, uo + lo * (un - uo), wo + lo * (wn - wo))) < 0)
                        goto oom;
                    *slot = (uint32_t)v;
                }
                if (!inside[a])
                    enter = np; /* the outline enters the hole here ... */
                else
                    exit_ = np; /* ... and leaves it here */
                poly[np++] = *slot;
            }
        }
        /* Between entering and leaving, the kept part's outline is the trim curve: its
         * vertices inside this triangle, in the direction that stays inside it. */
        if (simple && trim >= 0 && enter >= 0 && exit_ >= 0) {
            const fsp_trim *tr = &mask->trims[trim];
            int qa = nearest_segment(tr, m->params + 2 * poly[enter]);
            int qb = nearest_segment(tr, m->params + 2 * poly[exit_]);
            int dir, best = -1, cnt[2] = { 0, 0 }, ok[2] = { 1, 1 };
            for (dir = 0; dir < 2; dir++) {
                /* forward: vertices qa + 1 .. qb; backward: qa .. qb + 1 */
                int q = dir == 0 ? (qa + 1) % tr->n : qa, stop = dir == 0 ? (qb + 1) % tr->n : qb;
                while (q != stop && cnt[dir] <= tr->n) {
                    if (!in_triangle(tr->uw[q], m->params, tri))
                        ok[dir] = 0;
                    cnt[dir]++;
                    q = dir == 0 ? (q + 1) % tr->n : (q + tr->n - 1) % tr->n;
                }
            }
            if (ok[0] && (!ok[1] || cnt[0] <= cnt[1]))
                best = 0;
            else if (ok[1])
                best = 1;
            if (best >= 0 && cnt[best] > 0) {
                uint32_t tail[3 + 2 + 2 * FSP_TRIM_MAX_POINTS];
                int nt = np - enter - 1, q = best == 0 ? (qa + 1) % tr->n : qa, j;
                memcpy(tail, poly + enter + 1, sizeof(uint32_t) * (size_t)nt);
                np = enter + 1;
                for (j = 0; j < cnt[best]; j++) {
                    int v = add_vertex(m, &cap, mask, world, tr->uw[q][0], tr->uw[q][1]);
                    if (v < 0)
                        goto oom;
                    poly[np++] = (uint32_t)v;
                    q = best == 0 ? (q + 1) % tr->n : (q + tr->n - 1) % tr->n;
                }
                memcpy(poly + np, tail, sizeof(uint32_t) * (size_t)nt);
                np += nt;
            }
        }
        if (emit_polygon(m, &icap, poly, np) != 0)
            goto oom;
    }
    free(em.key);
    free(em.val);
    free(grid_idx);
    free(inside);
    if (cut) {
        free(cut->map.edge);
        free(cut->map.seg);
        free(cut->map.val);
        free(cut);
    }
    return 0;
oom:
    tool_error("out of memory");
fail:
    if (cut) {
        free(cut->map.edge);
        free(cut->map.seg);
        free(cut->map.val);
        free(cut);
    }
    free(em.key);
    free(em.val);
    free(grid_idx);
    free(inside);
    tool_mesh_free(m);
    return -1;
}

int tool_mesh_build(tool_mesh *m, const fsp_mask *mask, int nu, int nw)
{
    return tool_mesh_build_trims(m, mask, nu, nw, 1);
}

void tool_mesh_free(tool_mesh *m)
{
    free(m->positions);
    free(m->normals);
    free(m->texcoords);
    free(m->params);
    free(m->indices);
    memset(m, 0, sizeof *m);
}

int tool_morphs_build(tool_morphs *t, const tool_mesh *m, const fsp_mask *neutral,
                      const fsp_au_table *table, const fsp_au_weights *weights, int arkit)
{
    static fsp_mask dmask, posed;
    static fsp_real delta[FSP_MASK_ROWS][FSP_MASK_COLS][3];
    static fsp_real wn[3 * FSP_REFINE_MAX_CPS], wp[3 * FSP_REFINE_MAX_CPS];
    int a, r, c, i, k;
    memset(t, 0, sizeof *t);
    if (neutral->noverlays)
        fsp_refine_resolve(neutral, wn);
    for (a = 0; a < table->nau; a++) {
        fsp_au_weights one;
        fsp_surface ds;
        const char *ark = arkit ? fsp_au_arkit_name(table->au[a].id) : NULL;
        fsp_result res;
        fsp_au_weights_clear(&one);
        one.w[a] = 1.0;
        res = fsp_facs_displacement(delta, neutral, table, &one);
        if (res != FSP_OK) {
            tool_error("the mask has no face frame: %s", fsp_result_string(res));
            goto fail;
        }
        fsp_mask_init(&dmask);
        for (r = 0; r < FSP_MASK_ROWS; r++)
            for (c = 0; c < FSP_MASK_COLS; c++)
                memcpy(dmask.cp[r][c], delta[r][c], sizeof delta[r][c]);
        fsp_mask_surface(&dmask, &ds);
        fsp_facs_pose(&posed, neutral, table, &one);
        if (posed.noverlays)
            fsp_refine_resolve(&posed, wp);
        t->deltas[a] = malloc(sizeof(float) * 3 * (size_t)m->nverts);
        t->ndeltas[a] = malloc(sizeof(float) * 3 * (size_t)m->nverts);
        t->n = a + 1;
        if (!t->deltas[a] || !t->ndeltas[a]) {
            tool_error("out of memory");
            goto fail;
        }
        for (i = 0; i < m->nverts; i++) {
            fsp_real u = m->params[2 * i], w = m->params[2 * i + 1], d[FSP_MASK_DIM], p[FSP_MASK_DIM], n[3];
            /* positions: the base's displacement field itself, free of cancellation, and
             * the overlays' move (their offsets in the posed frames minus the neutral) */
            fsp_surface_eval(&ds, u, w, d, NULL, NULL);
            if (neutral->noverlays) {
                fsp_real on[6][3], op[6][3];
                fsp_refine_offset(neutral, wn, u, w, on);
                fsp_refine_offset(&posed, wp, u, w, op);
                for (k = 0; k < 3; k++)
                    d[k] += op[0][k] - on[0][k];
            }
            /* normals: those of the mask posed at intensity 1 minus the neutral ones */
            surface_at(&posed, posed.noverlays ? wp : NULL, u, w, p, n);
            for (k = 0; k < 3; k++) {
                t->deltas[a][3 * i + k] = (float)d[k];
                t->ndeltas[a][3 * i + k] = (float)n[k] - m->normals[3 * i + k];
            }
        }
        if (ark)
            snprintf(t->names[a], sizeof t->names[a], "%s", ark);
        else
            snprintf(t->names[a], sizeof t->names[a], "AU%s", table->au[a].id);
        t->weights[a] = weights ? (float)weights->w[a] : 0.0f;
    }
    return 0;
fail:
    tool_morphs_free(t);
    return -1;
}

void tool_morphs_free(tool_morphs *t)
{
    int a;
    for (a = 0; a < t->n; a++) {
        free(t->deltas[a]);
        free(t->ndeltas[a]);
        t->deltas[a] = t->ndeltas[a] = NULL;
    }
    t->n = 0;
}

/* ---- OBJ ---- */

int tool_write_obj(FILE *f, const tool_mesh *m, const char *mtllib)
{
    int i;
    fprintf(f, "# facerender export: tessellated facespline mask, %d vertices, %d triangles\n",
            m->nverts, m->ntris);
    if (mtllib && mtllib[0])
        fprintf(f, "mtllib %s\nusemtl face\n", mtllib);
    for (i = 0; i < m->nverts; i++)
        fprintf(f, "v %.9g %.9g %.9g\n", m->positions[3 * i], m->positions[3 * i + 1],
                m->positions[3 * i + 2]);
    /* OBJ puts the texture origin at the bottom left; the mask's t runs down the image. */
    for (i = 0; i < m->nverts; i++)
        fprintf(f, "vt %.9g %.9g\n", m->texcoords[2 * i], 1.0 - m->texcoords[2 * i + 1]);
    for (i = 0; i < m->nverts; i++)
        fprintf(f, "vn %.9g %.9g %.9g\n", m->normals[3 * i], m->normals[3 * i + 1],
                m->normals[3 * i + 2]);
    for (i = 0; i < m->ntris; i++) {
        unsigned a = m->indices[3 * i] + 1, b = m->indices[3 * i + 1] + 1,
                 c = m->indices[3 * i + 2] + 1;
        fprintf(f, "f %u/%u/%u %u/%u/%u %u/%u/%u\n", a, a, a, b, b, b, c, c, c);
    }
    return ferror(f) ? -1 : 0;
}

static int check_floats(const float *v, size_t n, int per, const char *what, const char *path)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (!isfinite(v[i])) {
            tool_error("%s: %s of vertex %zu: component %zu = %g is not finite (as a float); "
                       "nothing written", path, what, i / (size_t)per, i % (size_t)per,
                       (double)v[i]);
            return -1;
        }
    return 0;
}

int tool_mesh_check_finite(const tool_mesh *m, const tool_morphs *t, const char *path)
{
    size_t n = (size_t)m->nverts;
    int k;
    if (check_floats(m->positions, n * 3, 3, "position", path) ||
        check_floats(m->normals, n * 3, 3, "normal", path) ||
        check_floats(m->texcoords, n * 2, 2, "texture coordinate", path))
        return -1;
    for (k = 0; t && k < t->n; k++) {
        if (!isfinite(t->weights[k])) {
            tool_error("%s: morph target %s: weight %g is not finite; nothing written", path,
                       t->names[k], (double)t->weights[k]);
            return -1;
        }
        if (check_floats(t->deltas[k], n * 3, 3, t->names[k], path) ||
            check_floats(t->ndeltas[k], n * 3, 3, t->names[k], path))
            return -1;
    }
    return 0;
}

int tool_write_mtl(FILE *f, const char *texture)
{
    fprintf(f, "# facerender export\nnewmtl face\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nillum 1\n");
    if (texture && texture[0])
        fprintf(f, "map_Kd %s\n", texture);
    return ferror(f) ? -1 : 0;
}

/* ---- PLY (binary little endian) ---- */

static void put_u32(FILE *f, uint32_t v)
{
    unsigned char b[4];
    b[0] = (unsigned char)(v & 0xff);
    b[1] = (unsigned char)((v >> 8) & 0xff);
    b[2] = (unsigned char)((v >> 16) & 0xff);
    b[3] = (unsigned char)((v >> 24) & 0xff);
    fwrite(b, 1, 4, f);
}

static void put_f32(FILE *f, float x)
{
    uint32_t v;
    memcpy(&v, &x, 4);
    put_u32(f, v);
}

int tool_write_ply(FILE *f, const tool_mesh *m, const char *texture)
{
    int i;
    fprintf(f, "ply\nformat binary_little_endian 1.0\ncomment facerender export: tessellated facespline mask\n");
    if (texture && texture[0])
        fprintf(f, "comment TextureFile %s\n", texture);
    fprintf(f, "element vertex %d\n"
               "property float x\nproperty float y\nproperty float z\n"
               "property float nx\nproperty float ny\nproperty float nz\n"
               "property float s\nproperty float t\n"
               "element face %d\nproperty list uchar uint vertex_indices\nend_header\n",
            m->nverts, m->ntris);
    for (i = 0; i < m->nverts; i++) {
        put_f32(f, m->positions[3 * i]);
        put_f32(f, m->positions[3 * i + 1]);
        put_f32(f, m->positions[3 * i + 2]);
        put_f32(f, m->normals[3 * i]);
        put_f32(f, m->normals[3 * i + 1]);
        put_f32(f, m->normals[3 * i + 2]);
        put_f32(f, m->texcoords[2 * i]);
        put_f32(f, 1.0f - m->texcoords[2 * i + 1]);
    }
    for (i = 0; i < m->ntris; i++) {
        fputc(3, f);
        put_u32(f, m->indices[3 * i]);
        put_u32(f, m->indices[3 * i + 1]);
        put_u32(f, m->indices[3 * i + 2]);
    }
    return ferror(f) ? -1 : 0;
}

/* ---- glTF 2.0 ---- */

const char *tool_image_mime(const unsigned char *d, size_t n)
{
    if (n >= 8 && !memcmp(d, "\x89PNG\r\n\x1a\n", 8))
        return "image/png";
    if (n >= 3 && d[0] == 0xff && d[1] == 0xd8 && d[2] == 0xff)
        return "image/jpeg";
    return NULL;
}

/* The binary buffer: indices, positions, normals, texcoords, the targets, the image. */
typedef struct gl_layout {
    size_t off[4 + 2 * FSP_AU_MAX + 1], len[4 + 2 * FSP_AU_MAX + 1];
    int nviews;
    size_t total;
} gl_layout;

static size_t pad4(size_t n)
{
    return (n + 3) & ~(size_t)3;
}

static void put_le32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)(v & 0xff);
    p[1] = (unsigned char)((v >> 8) & 0xff);
    p[2] = (unsigned char)((v >> 16) & 0xff);
    p[3] = (unsigned char)((v >> 24) & 0xff);
}

static void put_floats(unsigned char *p, const float *v, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        uint32_t u;
        memcpy(&u, &v[i], 4);
        put_le32(p + 4 * i, u);
    }
}

static void minmax(const float *v, int n, int dim, float *lo, float *hi)
{
    int i, k;
    for (k = 0; k < dim; k++) {
        lo[k] = FLT_MAX;
        hi[k] = -FLT_MAX;
    }
    for (i = 0; i < n; i++)
        for (k = 0; k < dim; k++) {
            float x = v[dim * i + k];
            if (x < lo[k])
                lo[k] = x;
            if (x > hi[k])
                hi[k] = x;
        }
    if (n == 0)
        for (k = 0; k < dim; k++)
            lo[k] = hi[k] = 0;
}

/* A JSON string (names are ours, URIs percent-encoded by the caller). */
static void json_str(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            fprintf(f, "\\%c", c);
        else if (c < 0x20)
            fprintf(f, "\\u%04x", c);
        else
            fputc(c, f);
    }
    fputc('"', f);
}

/* A relative URI reference: RFC 3986 unreserved characters and '/' as they are, the rest
 * percent-encoded. */
static void json_uri(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
            c == '-' || c == '.' || c == '_' || c == '~' || c == '/')
            fputc(c, f);
        else
            fprintf(f, "%%%02X", c);
    }
    fputc('"', f);
}

static void base64(FILE *f, const unsigned char *d, size_t n)
{
    static const char tab[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    size_t i;
    for (i = 0; i + 2 < n; i += 3) {
        uint32_t v = (uint32_t)d[i] << 16 | (uint32_t)d[i + 1] << 8 | d[i + 2];
        fputc(tab[v >> 18], f);
        fputc(tab[(v >> 12) & 63], f);
        fputc(tab[(v >> 6) & 63], f);
        fputc(tab[v & 63], f);
    }
    if (n - i == 1) {
        uint32_t v = (uint32_t)d[i] << 16;
        fputc(tab[v >> 18], f);
        fputc(tab[(v >> 12) & 63], f);
        fputs("==", f);
    } else if (n - i == 2) {
        uint32_t v = (uint32_t)d[i] << 16 | (uint32_t)d[i + 1] << 8;
        fputc(tab[v >> 18], f);
        fputc(tab[(v >> 12) & 63], f);
        fputc(tab[(v >> 6) & 63], f);
        fputc('=', f);
    }
}

static void write_json(FILE *f, const tool_mesh *m, const tool_gltf_desc *d, const gl_layout *L,
                       int image_view)
{
    const tool_morphs *mo = d->morphs;
    int ntargets = mo ? mo->n : 0, i, acc;
    float lo[3], hi[3];
    int textured = (d->binary && image_view >= 0) || (!d->binary && d->texture_uri && d->texture_uri[0]);

    fprintf(f, "{\"asset\":{\"version\":\"2.0\",\"generator\":\"facerender %s\"},", FSP_VERSION_STRING);
    fprintf(f, "\"scene\":0,\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0,\"name\":\"face\"}],");
    /* the mesh */
    fprintf(f, "\"meshes\":[{\"name\":\"face\",\"primitives\":[{\"attributes\":"
               "{\"POSITION\":1,\"NORMAL\":2,\"TEXCOORD_0\":3},\"indices\":0,\"material\":0,\"mode\":4");
    if (ntargets) {
        fprintf(f, ",\"targets\":[");
        for (i = 0; i < ntargets; i++)
            fprintf(f, "%s{\"POSITION\":%d,\"NORMAL\":%d}", i ? "," : "", 4 + 2 * i, 5 + 2 * i);
        fprintf(f, "]");
    }
    fprintf(f, "}]");
    if (ntargets) {
        fprintf(f, ",\"weights\":[");
        for (i = 0; i < ntargets; i++)
            fprintf(f, "%s%.9g", i ? "," : "", mo->weights[i]);
        fprintf(f, "],\"extras\":{\"targetNames\":[");
        for (i = 0; i < ntargets; i++) {
            if (i)
                fputc(',', f);
            json_str(f, mo->names[i]);
        }
        fprintf(f, "]}");
    }
    fprintf(f, "}],");
    /* material, texture */
    fprintf(f, "\"materials\":[{\"name\":\"skin\",\"doubleSided\":true,\"pbrMetallicRoughness\":{");
    if (textured)
        fprintf(f, "\"baseColorTexture\":{\"index\":0},");
    fprintf(f, "\"metallicFactor\":0,\"roughnessFactor\":0.8}}],");
    if (textured) {
        fprintf(f, "\"samplers\":[{\"magFilter\":9729,\"minFilter\":9987,\"wrapS\":33071,\"wrapT\":33071}],"
                   "\"textures\":[{\"sampler\":0,\"source\":0}],\"images\":[{");
        if (d->binary)
            fprintf(f, "\"bufferView\":%d,\"mimeType\":\"%s\"", image_view, d->image_mime);
        else {
            fprintf(f, "\"uri\":");
            json_uri(f, d->texture_uri);
        }
        fprintf(f, "}],");
    }
    /* buffer views */
    fprintf(f, "\"bufferViews\":[");
    for (i = 0; i < L->nviews; i++) {
        fprintf(f, "%s{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu", i ? "," : "", L->off[i],
                L->len[i]);
        if (i == 0)
            fprintf(f, ",\"target\":34963");
        else if (i != image_view)
            fprintf(f, ",\"target\":34962");
        fprintf(f, "}");
    }
    fprintf(f, "],");
    /* accessors */
    fprintf(f, "\"accessors\":[{\"bufferView\":0,\"componentType\":5125,\"count\":%d,\"type\":\"SCALAR\"}",
            3 * m->ntris);
    minmax(m->positions, m->nverts, 3, lo, hi);
    fprintf(f, ",{\"bufferView\":1,\"componentType\":5126,\"count\":%d,\"type\":\"VEC3\","
               "\"min\":[%.9g,%.9g,%.9g],\"max\":[%.9g,%.9g,%.9g]}",
            m->nverts, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
    fprintf(f, ",{\"bufferView\":2,\"componentType\":5126,\"count\":%d,\"type\":\"VEC3\"}", m->nverts);
    fprintf(f, ",{\"bufferView\":3,\"componentType\":5126,\"count\":%d,\"type\":\"VEC2\"}", m->nverts);
    for (acc = 0; acc < ntargets; acc++) {
        minmax(mo->deltas[acc], m->nverts, 3, lo, hi);
        fprintf(f, ",{\"bufferView\":%d,\"componentType\":5126,\"count\":%d,\"type\":\"VEC3\","
                   "\"min\":[%.9g,%.9g,%.9g],\"max\":[%.9g,%.9g,%.9g],\"name\":",
                4 + 2 * acc, m->nverts, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
        json_str(f, mo->names[acc]);
        fprintf(f, "},{\"bufferView\":%d,\"componentType\":5126,\"count\":%d,\"type\":\"VEC3\"}",
                5 + 2 * acc, m->nverts);
    }
    fprintf(f, "],\"buffers\":[{\"byteLength\":%zu", L->total);
    if (!d->binary) {
        fprintf(f, ",\"uri\":\"data:application/octet-stream;base64,");
        /* the caller writes the base64 and the closing */
        return;
    }
    fprintf(f, "}]}");
}

int tool_write_gltf(FILE *f, const tool_mesh *m, const tool_gltf_desc *d)
{
    gl_layout L;
    unsigned char *bin;
    int ntargets = d->morphs ? d->morphs->n : 0, i, image_view = -1;
    size_t pos = 0;
    memset(&L, 0, sizeof L);
#define VIEW(bytes)                                                                            \
    do {                                                                                       \
        L.off[L.nviews] = pos;                                                                 \
        L.len[L.nviews] = (bytes);                                                             \
        pos = pad4(pos + (bytes));                                                             \
        L.nviews++;                                                                            \
    } while (0)
    VIEW(sizeof(uint32_t) * 3 * (size_t)m->ntris);
    VIEW(sizeof(float) * 3 * (size_t)m->nverts);
    VIEW(sizeof(float) * 3 * (size_t)m->nverts);
    VIEW(sizeof(float) * 2 * (size_t)m->nverts);
    for (i = 0; i < 2 * ntargets; i++)
        VIEW(sizeof(float) * 3 * (size_t)m->nverts);
    if (d->binary && d->image && d->image_len && d->image_mime) {
        image_view = L.nviews;
        VIEW(d->image_len);
    }
#undef VIEW
    L.total = pos;
    bin = calloc(1, pos ? pos : 1);
    if (!bin) {
        tool_error("out of memory");
        return -1;
    }
    for (i = 0; i < 3 * m->ntris; i++)
        put_le32(bin + L.off[0] + 4 * (size_t)i, m->indices[i]);
    put_floats(bin + L.off[1], m->positions, 3 * (size_t)m->nverts);
    put_floats(bin + L.off[2], m->normals, 3 * (size_t)m->nverts);
    put_floats(bin + L.off[3], m->texcoords, 2 * (size_t)m->nverts);
    for (i = 0; i < ntargets; i++) {
        put_floats(bin + L.off[4 + 2 * i], d->morphs->deltas[i], 3 * (size_t)m->nverts);
        put_floats(bin + L.off[5 + 2 * i], d->morphs->ndeltas[i], 3 * (size_t)m->nverts);
    }
    if (image_view >= 0)
        memcpy(bin + L.off[image_view], d->image, d->image_len);

    if (!d->binary) {
        write_json(f, m, d, &L, image_view);
        base64(f, bin, L.total);
        fprintf(f, "\"}]}\n");
    } else {
        /* GLB: header, JSON chunk padded with spaces, BIN chunk padded with zeros. */
        char *json = NULL;
        size_t jlen = 0, jpad;
        unsigned char h[12], ch[8];
        FILE *mf = open_memstream(&json, &jlen);
        if (!mf) {
            free(bin);
            tool_error("out of memory");
            return -1;
        }
        write_json(mf, m, d, &L, image_view);
        fclose(mf);
        jpad = pad4(jlen);
        memcpy(h, "glTF", 4);
        put_le32(h + 4, 2);
        put_le32(h + 8, (uint32_t)(12 + 8 + jpad + 8 + L.total));
        fwrite(h, 1, 12, f);
        put_le32(ch, (uint32_t)jpad);
        memcpy(ch + 4, "JSON", 4);
        fwrite(ch, 1, 8, f);
        fwrite(json, 1, jlen, f);
        for (; jlen < jpad; jlen++)
            fputc(' ', f);
        put_le32(ch, (uint32_t)L.total);
        memcpy(ch + 4, "BIN\0", 4);
        fwrite(ch, 1, 8, f);
        fwrite(bin, 1, L.total, f);
        free(json);
    }
    free(bin);
    return ferror(f) ? -1 : 0;
}
