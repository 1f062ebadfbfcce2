/* src/clip/dual.c — the dual-plane methods (the line as the intersection of two planes
 * through it; the vertices classified by their two plane values), and the two planes
 * themselves. */
#include <stdint.h>

#include "clip_int.h"

#define UNIT FSPI_CLIP_UNIT

static void cross(double r[3], const double a[3], const double b[3])
{
    r[0] = a[1] * b[2] - a[2] * b[1];
    r[1] = a[2] * b[0] - a[0] * b[2];
    r[2] = a[0] * b[1] - a[1] * b[0];
}

void fspi_clip_make_duals(fspi_clip_duals *D, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    double e[3] = { 0, 0, 0 }, w[3], n2, ss, inv, p1;
    int m = 0, i;
    /* u1 = s x (g - p), the normal of the plane through the line and g (s x (g - q) for
     * the point q of the line nearest g is the same vector); u2 = s x u1 / |s|, a unit
     * vector since u1 is one and orthogonal to s. The planes pass through p itself, so no
     * point of the line is computed: two square roots, two divisions. */
    ss = L->s[0] * L->s[0] + L->s[1] * L->s[1] + L->s[2] * L->s[2];
    for (i = 0; i < 3; i++)
        w[i] = P->g[i] - L->p[i];
    cross(D->u1, L->s, w);
    n2 = D->u1[0] * D->u1[0] + D->u1[1] * D->u1[1] + D->u1[2] * D->u1[2];
    /* |u1| = |s| dist(g, line): the line passes within 1e-3 R of g (or NaN) */
    if (!(n2 > 1e-6 * P->radius * P->radius * ss)) {
        for (i = 1; i < 3; i++)
            if (fabs(L->s[i]) < fabs(L->s[m]))
                m = i;
        e[m] = 1;
        cross(D->u1, L->s, e);
        n2 = D->u1[0] * D->u1[0] + D->u1[1] * D->u1[1] + D->u1[2] * D->u1[2];
    }
    inv = 1 / sqrt(n2);
    for (i = 0; i < 3; i++)
        D->u1[i] *= inv;
    cross(D->u2, L->s, D->u1);
    inv = 1 / sqrt(ss);
    for (i = 0; i < 3; i++)
        D->u2[i] *= inv;
    D->o1 = D->u1[0] * L->p[0] + D->u1[1] * L->p[1] + D->u1[2] * L->p[2];
    D->o2 = D->u2[0] * L->p[0] + D->u2[1] * L->p[1] + D->u2[2] * L->p[2];
    p1 = fabs(L->p[0]) + fabs(L->p[1]) + fabs(L->p[2]);
    /* σ = u . x - o rounds by a few u (|x|_1 + |p|_1); u's own rounding (its length and
     * its angle to s, a few u each) moves σ at the points of the line near the polyhedron,
     * |t s| <= |p| + |x|, by as much again. 192u (|p|_1 + vmax1) covers both many times,
     * and is at least the bound of the planes through the nearest point q that this
     * replaces (64u (|p|_1 + |tc| |s|_1 + vmax1), |tc| |s|_1 <= sqrt 3 (|p|_1 + vmax1)). */
    D->delta = P->delta + 192 * UNIT * (p1 + P->vmax1);
}

/* Ends a dual-plane search that found the facets fa, fb containing the line points
 * (or none): orders them by n · s and finishes through their planes. */
int fspi_clip_dual_finish(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                          int fa, int fb)
{
    fspi_clip_qbounds q;
    const fsp_real *na, *nb;
    double aa, ba, ab, bb;
    fspi_clip_make_bounds(&q, P, L);
    na = P->pl + 4 * fa;
    nb = P->pl + 4 * fb;
    ba = na[0] * L->s[0] + na[1] * L->s[1] + na[2] * L->s[2];
    bb = nb[0] * L->s[0] + nb[1] * L->s[1] + nb[2] * L->s[2];
    aa = na[3] - (na[0] * L->p[0] + na[1] * L->p[1] + na[2] * L->p[2]);
    ab = nb[3] - (nb[0] * L->p[0] + nb[1] * L->p[1] + nb[2] * L->p[2]);
    if (ba > q.bth && bb < -q.bth)
        return fspi_clip_finish(res, P, L, &q, ab / bb, fb, aa / ba, fa);
    if (ba < -q.bth && bb > q.bth)
        return fspi_clip_finish(res, P, L, &q, aa / ba, fa, ab / bb, fb);
    return fspi_clip_exact_query(res, P, L);
}

/* The facet search shared by methods 3 and 4: s1 holds σ1 of every vertex; s2 holds σ2
 * of every vertex (method 3) or is NULL (method 4: σ2 at crossing edges only). */
static int dual_search(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                       const fspi_clip_duals *D, const double *s1, const double *s2)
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
                double s2a = s2 ? s2[a] : fspi_clip_sig(D->u2, D->o2, P, a);
                double s2b = s2 ? s2[b] : fspi_clip_sig(D->u2, D->o2, P, b);
                if (nx == 2)
                    return fspi_clip_exact_query(res, P, L);
                x[nx++] = fspi_clip_crossing(s1[a], s2a, s1[b], s2b);
            }
        }
        if (nx != 2 || fabs(x[0]) < delta || fabs(x[1]) < delta)
            return fspi_clip_exact_query(res, P, L);
        if ((x[0] > 0) != (x[1] > 0))
            found[nfound++] = f;
    }
    if (nfound == 0)
        return fspi_clip_miss(res);
    if (nfound == 1)
        return fspi_clip_exact_query(res, P, L);
    return fspi_clip_dual_finish(res, P, L, found[0], found[1]);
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
    fspi_clip_duals D;
    double *s1, *s2;
    int v, near = 0;
    assert(res && P && scratch);
    fspi_clip_check_line(L);
    if (fspi_clip_is_point(L))
        return fspi_clip_exact_query(res, P, L);
    if (fspi_clip_outside_sphere(P, L))
        return fspi_clip_miss(res);
    fspi_clip_make_duals(&D, P, L);
    s1 = scratch_reals(scratch);
    s2 = s1 + P->nv;
    for (v = 0; v < P->nv; v++) {
        s1[v] = D.u1[0] * P->vx[v] + D.u1[1] * P->vy[v] + D.u1[2] * P->vz[v] - D.o1;
        s2[v] = D.u2[0] * P->vx[v] + D.u2[1] * P->vy[v] + D.u2[2] * P->vz[v] - D.o2;
        near |= (fabs(s1[v]) < D.delta) & (fabs(s2[v]) < D.delta);
    }
    if (near) /* a vertex on the line: its side of ρ1 decides */
        return fspi_clip_exact_query(res, P, L);
    return dual_search(res, P, L, &D, s1, s2);
}

int fsp_clip_dual_plane_cut(fsp_clip_result *res, const fsp_clip_poly *P,
                            const fsp_clip_line *L, void *scratch)
{
    fspi_clip_duals D;
    double *s1;
    int v, near = 0;
    assert(res && P && scratch);
    fspi_clip_check_line(L);
    if (fspi_clip_is_point(L))
        return fspi_clip_exact_query(res, P, L);
    if (fspi_clip_outside_sphere(P, L))
        return fspi_clip_miss(res);
    fspi_clip_make_duals(&D, P, L);
    s1 = scratch_reals(scratch);
    for (v = 0; v < P->nv; v++) {
        s1[v] = D.u1[0] * P->vx[v] + D.u1[1] * P->vy[v] + D.u1[2] * P->vz[v] - D.o1;
        near |= fabs(s1[v]) < D.delta;
    }
    if (near) /* a vertex on ρ1: is it on the line? */
        for (v = 0; v < P->nv; v++)
            if (fabs(s1[v]) < D.delta && fabs(fspi_clip_sig(D.u2, D.o2, P, v)) < D.delta)
                return fspi_clip_exact_query(res, P, L);
    return dual_search(res, P, L, &D, s1, NULL);
}
