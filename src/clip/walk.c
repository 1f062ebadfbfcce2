/* src/clip/walk.c — fsp_clip_walk: a walk over facet adjacency along the section of the
 * polyhedron by one plane through the line, from the starts the direction map gives. */
#include "clip_int.h"

/* The walk reads only the half-edge records P->he (build.c): each holds its origin's
 * coordinates with its next and twin, so a σ costs one load, mostly from the cache line
 * the previous one came from (a facet's records are adjacent, facets in Morton order).
 *
 * A walker on the section polygon P ∩ ρ1: the record h across ρ1 by which it enters the
 * facet hfacet[h], σ1 and σ2 at the edge's ends a = origin of h and b = origin of
 * he[h].next, and x = σ2 where the edge crosses ρ1. */
typedef struct walker {
    int h;
    double s1a, s2a, s1b, s2b, x;
} walker;

/* σ of the origin of a record. */
static inline double hsig(const double u[3], double o, const fspi_clip_hedge *e)
{
    return u[0] * e->x + u[1] * e->y + u[2] * e->z - o;
}

/* The walker on half-edge h (which crosses ρ1): its σ values, and x. Returns 0, or -2 when
 * an end lies on the line or the crossing is too close to the line to call. */
static int walker_at(walker *w, const fsp_clip_poly *P, const fspi_clip_duals *D, int h)
{
    const double delta = D->delta;
    const fspi_clip_hedge *a = P->he + h, *b = P->he + a->next;
    w->h = h;
    w->s1a = hsig(D->u1, D->o1, a);
    w->s2a = hsig(D->u2, D->o2, a);
    w->s1b = hsig(D->u1, D->o1, b);
    w->s2b = hsig(D->u2, D->o2, b);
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
    int g = P->he[w->h].next, first = 1, n;
    double s1a = w->s1b, s2a = w->s2b, s1b, s2b = 0, xg;
    for (;;) {
        n = P->he[g].next;
        if (n == w->h) { /* the closing edge ends where the entering edge starts */
            s1b = w->s1a;
            s2b = w->s2a;
            break;
        }
        s1b = hsig(D->u1, D->o1, P->he + n);
        if ((s1a >= 0) != (s1b >= 0)) {
            s2b = hsig(D->u2, D->o2, P->he + n);
            break;
        }
        g = n;
        s1a = s1b;
        first = 0;
    }
    if ((s1a >= 0) == (s1b >= 0))
        return -2; /* no second crossing: inconsistent */
    if (!first)
        s2a = hsig(D->u2, D->o2, P->he + g);
    if ((fabs(s1a) < delta && fabs(s2a) < delta) || (fabs(s1b) < delta && fabs(s2b) < delta))
        return -2; /* a vertex on the line */
    xg = fspi_clip_crossing(s1a, s2a, s1b, s2b);
    if (fabs(xg) < delta)
        return -2;
    if ((w->x > 0) != (xg > 0))
        return P->hfacet[w->h];
    /* Into the next facet through the twin of g, which runs from n's origin to g's. */
    w->h = P->he[g].twin;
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
    r.h = P->he[w->h].twin;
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
        int last = P->hfacet[ww[k].h] == P->hfacet[other->h];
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

/* Descends |σ1| over the vertex graph from the origin of record h0 until an edge crosses
 * ρ1 (a linear function has no local minimum on a convex polyhedron other than the global
 * one): puts the walker on that edge and returns 0 (or -2 from walker_at); 1 when ρ1
 * misses the polyhedron; -2 when that is too close to call. The records leaving a vertex
 * are h, he[he[h].twin].next, ... */
static int descend(walker *w, const fsp_clip_poly *P, const fspi_clip_duals *D, int h0)
{
    double sv = hsig(D->u1, D->o1, P->he + h0);
    int steps;
    for (steps = 0; steps <= P->nv; steps++) {
        int best = -1, h = h0, cls = sv >= 0;
        double bs = fabs(sv);
        do {
            const int u = P->he[h].next;
            const double su = hsig(D->u1, D->o1, P->he + u);
            if ((su >= 0) != cls)
                return walker_at(w, P, D, h);
            if (fabs(su) < bs) {
                bs = fabs(su);
                best = u;
            }
            h = P->he[P->he[h].twin].next;
        } while (h != h0);
        if (best < 0)
            return fabs(sv) > D->delta ? 1 : -2;
        h0 = best;
        sv = hsig(D->u1, D->o1, P->he + h0);
    }
    return -2;
}

/* The part of the walk before the walk: the rejection tests and the two starts. Returns
 * 1 with start[] set, 0 for a certified miss, -1 for a point (the exact path's). */
static int walk_starts(int start[2], const fsp_clip_poly *P, const fsp_clip_line *L)
{
    double q[3], u[3], uu, qu, qq, tm, h2, h;
    int i, r;
    fspi_clip_check_line(L);
    if (fspi_clip_is_point(L))
        return -1;
    if (fspi_clip_outside_sphere(P, L) || fspi_clip_outside_box(P, L))
        return 0;
    /* Two starts: the records the direction map gives where the line meets the bounding
     * sphere of the polyhedron scaled to a unit box (so a long or flat polyhedron is as
     * round as a sphere there), near where it enters and where it leaves the polyhedron
     * when it hits. */
    for (i = 0; i < 3; i++) {
        q[i] = (L->p[i] - P->c[i]) * P->ninv[i];
        u[i] = L->s[i] * P->ninv[i];
    }
    uu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    qu = q[0] * u[0] + q[1] * u[1] + q[2] * u[2];
    tm = -qu / uu;
    qq = q[0] * q[0] + q[1] * q[1] + q[2] * q[2];
    /* The line passes outside that sphere, which holds every vertex (nradius is their
     * largest distance raised by 1e-6, far beyond the rounding of both sides here, which
     * 32u qq bounds): a miss. For a long or flat polyhedron this sphere (an ellipsoid)
     * is far tighter than the bounding sphere and box, and the lines it rejects are those
     * that would walk a whole section to find nothing. */
    if (qq + qu * tm > P->nradius * P->nradius + 32 * FSPI_CLIP_UNIT * qq)
        return 0;
    h2 = (P->nradius * P->nradius - (qq + qu * tm)) / uu;
    h = h2 > 0 ? sqrt(h2) : 0;
    for (r = 0; r < 2; r++) {
        double t = r ? tm + h : tm - h, d[3];
        for (i = 0; i < 3; i++)
            d[i] = q[i] + t * u[i];
        start[r] = P->cmap[fspi_clip_cmap_cell(P, d)];
    }
    return 1;
}

/* The walk from the two starts. */
static int walk_from(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                     const int start[2])
{
    fspi_clip_duals D;
    walker wa, wb, oa, ob;
    int r, fa, fb;
    fspi_clip_make_duals(&D, P, L);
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

int fsp_clip_walk(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    int start[2], r;
    assert(res && P);
    r = walk_starts(start, P, L);
    if (r <= 0)
        return r < 0 ? fspi_clip_exact_query(res, P, L) : fspi_clip_miss(res);
    return walk_from(res, P, L, start);
}

/* The batch: the starts of the line AHEAD lines on are found (their direction-map cells
 * read) and their records fetched while this line walks, so the first cache misses of
 * later walks overlap the work of this one. */
#define AHEAD 4
#if defined(__GNUC__)
#define PREFETCH(p) __builtin_prefetch(p)
#else
#define PREFETCH(p) ((void)(p))
#endif

size_t fspi_clip_walk_batch(fsp_clip_result *res, const fsp_clip_poly *P,
                            const fsp_clip_line *L, size_t n)
{
    int start[AHEAD][2], state[AHEAD];
    size_t i, hits = 0;
    for (i = 0; i < n && i < AHEAD; i++)
        state[i] = walk_starts(start[i], P, L + i);
    for (i = 0; i < n; i++) {
        const size_t k = i % AHEAD;
        int st = state[k], s0 = start[k][0], s1 = start[k][1];
        if (i + AHEAD < n) {
            state[k] = walk_starts(start[k], P, L + i + AHEAD);
            if (state[k] > 0) {
                PREFETCH(P->he + start[k][0]);
                PREFETCH(P->he + start[k][1]);
            }
        }
        if (st > 0) {
            const int s[2] = { s0, s1 };
            hits += (size_t)walk_from(res + i, P, L + i, s);
        } else if (st < 0) {
            hits += (size_t)fspi_clip_exact_query(res + i, P, L + i);
        } else {
            fspi_clip_miss(res + i);
        }
    }
    return hits;
}
