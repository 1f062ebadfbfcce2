/* src/clip/walk.c — fsp_clip_walk: a walk over facet adjacency along the section of the
 * polyhedron by one plane through the line, from the starts the direction map gives. */
#include "clip_int.h"

/* A walker on the section polygon P ∩ ρ1: the half-edge h across ρ1 by which it enters
 * the facet cfacet[h], σ1 and σ2 at the edge's ends a = fv[h] and b = fv[cnext[h]], and
 * x = σ2 where the edge crosses ρ1. */
typedef struct walker {
    int h;
    double s1a, s2a, s1b, s2b, x;
} walker;

/* The walker on half-edge h (which crosses ρ1): its σ values, and x. Returns 0, or -2 when
 * an end lies on the line or the crossing is too close to the line to call. */
static int walker_at(walker *w, const fsp_clip_poly *P, const fspi_clip_duals *D, int h)
{
    const double delta = D->delta;
    int a = P->fv[h], b = P->fv[P->cnext[h]];
    w->h = h;
    w->s1a = fspi_clip_sig(D->u1, D->o1, P, a);
    w->s2a = fspi_clip_sig(D->u2, D->o2, P, a);
    w->s1b = fspi_clip_sig(D->u1, D->o1, P, b);
    w->s2b = fspi_clip_sig(D->u2, D->o2, P, b);
    if ((fabs(w->s1a) < delta && fabs(w->s2a) < delta) ||
        (fabs(w->s1b) < delta && fabs(w->s2b) < delta))
        return -2; /* a vertex on the line */
    w->x = fspi_clip_crossing(w->s1a, w->s2a, w->s1b, w->s2b);
    return fabs(w->x) < delta ? -2 : 0;
}

/* The walker's facet: its other edge across ρ1. Returns the facet when σ2 changes sign
 * between the two crossings (the line passes through the facet), -2 when a decision is
 * too close, else moves the walker through that edge into the next facet and returns -3.
 * The entering edge's σ values are reused, so a triangle costs two σ evaluations. */
static int walk_step(walker *w, const fsp_clip_poly *P, const fspi_clip_duals *D)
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
        s1b = fspi_clip_sig(D->u1, D->o1, P, P->fv[n]);
        if ((s1a >= 0) != (s1b >= 0)) {
            s2b = fspi_clip_sig(D->u2, D->o2, P, P->fv[n]);
            break;
        }
        g = n;
        s1a = s1b;
        first = 0;
    }
    if ((s1a >= 0) == (s1b >= 0))
        return -2; /* no second crossing: inconsistent */
    if (!first)
        s2a = fspi_clip_sig(D->u2, D->o2, P, P->fv[g]);
    if ((fabs(s1a) < delta && fabs(s2a) < delta) || (fabs(s1b) < delta && fabs(s2b) < delta))
        return -2; /* a vertex on the line */
    xg = fspi_clip_crossing(s1a, s2a, s1b, s2b);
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
static int walk_near(walker *other, const fsp_clip_poly *P, const fspi_clip_duals *D, const walker *w)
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
static int walk_on(walker *w, const fsp_clip_poly *P, const fspi_clip_duals *D, int not)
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
static int descend(walker *w, const fsp_clip_poly *P, const fspi_clip_duals *D, int v)
{
    double sv = fspi_clip_sig(D->u1, D->o1, P, v);
    int steps;
    for (steps = 0; steps <= P->nv; steps++) {
        int best = -1, h, h0, cls = sv >= 0;
        double bs = fabs(sv);
        h = h0 = P->vcorner[v];
        do {
            int u = P->fv[P->cnext[h]];
            double su = fspi_clip_sig(D->u1, D->o1, P, u);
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
        sv = fspi_clip_sig(D->u1, D->o1, P, v);
    }
    return -2;
}

int fsp_clip_walk(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    fspi_clip_duals D;
    walker wa, wb, oa, ob;
    int i, r, fa, fb, start[2];
    double w[3], ss, ws, tm, h2, h;
    assert(res && P);
    fspi_clip_check_line(L);
    if (fspi_clip_is_point(L))
        return fspi_clip_exact_query(res, P, L);
    if (fspi_clip_outside_sphere(P, L) || fspi_clip_outside_box(P, L))
        return fspi_clip_miss(res);
    fspi_clip_make_duals(&D, P, L);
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
        start[r] = P->cmap[fspi_clip_cmap_cell(P, d)];
    }
    /* From the first start, the nearer of the facets the line passes through. */
    r = descend(&wa, P, &D, start[0]);
    if (r != 0)
        return r == 1 ? fspi_clip_miss(res) : fspi_clip_exact_query(res, P, L);
    fa = walk_near(&oa, P, &D, &wa);
    if (fa == -1)
        return fspi_clip_miss(res);
    if (fa < 0)
        return fspi_clip_exact_query(res, P, L);
    /* From the second, the nearer again. When that is the first one (or the second start
     * is no help: a vertex near the line lies at one of the two facets, where the walk
     * meets it too), the walker from the first start that went the other way goes on to
     * the second. */
    r = descend(&wb, P, &D, start[1]);
    fb = r == 0 ? walk_near(&ob, P, &D, &wb) : -2;
    if (fb < 0 || fb == fa)
        fb = walk_on(&oa, P, &D, fa);
    if (fb < 0)
        return fspi_clip_exact_query(res, P, L);
    return fspi_clip_dual_finish(res, P, L, fa, fb);
}
