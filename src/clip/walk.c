/* src/clip/walk.c — fsp_clip_walk: a walk over facet adjacency along the section of the
 * polyhedron by one plane through the line, from the starts the direction map gives. */
#include "clip_int.h"

/* The step of the walk, inlined into its two loops so the walker stays in registers
 * (GCC would call it: 6 % more instructions a line). */
#if defined(__GNUC__)
#define ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define ALWAYS_INLINE inline
#endif

/* The walk reads only the half-edge records P->he (build.c): each holds its origin's
 * coordinates with its next and twin, so a σ costs one load, mostly from the cache line
 * the previous one came from (a facet's records are adjacent, facets in Morton order).
 *
 * A walker on the section polygon P ∩ ρ1: the record h across ρ1 by which it enters the
 * facet hfacet[h], σ1 and σ2 at the edge's ends a = origin of h and b = origin of
 * he[h].next, and x = xn / xd, σ2 where the edge crosses ρ1 (kept as a fraction: the walk
 * needs its sign, and its size only once). */
typedef struct walker {
    int h;
    double s1a, s2a, s1b, s2b, xn, xd;
} walker;

/* The crossing's fraction, xd = σ1b - σ1a != 0 (σ1 has a different sign at each end). */
static inline void crossing(double *xn, double *xd, double s1a, double s2a, double s1b, double s2b)
{
    *xn = s2a * s1b - s2b * s1a;
    *xd = s1b - s1a;
}

/* |x| < delta, the crossing too close to the line to call (|xn| < delta |xd| is that up to
 * a rounding or two, far inside the margin delta holds). */
static inline int too_close(double xn, double xd, double delta)
{
    return fabs(xn) < delta * fabs(xd);
}

static inline int positive(double xn, double xd)
{
    return (xn > 0) == (xd > 0);
}

/* σ of the origin of a record. */
static inline double hsig(const double u[3], double o, const fspi_clip_hedge *e)
{
    return u[0] * e->x + u[1] * e->y + u[2] * e->z - o;
}

/* The walker on half-edge h, which crosses ρ1, from σ1 and σ2 at its ends. Returns 0, or
 * -2 when an end lies on the line or the crossing is too close to the line to call. */
static int walker_set(walker *w, const fspi_clip_duals *D, int h, double s1a, double s2a,
                      double s1b, double s2b)
{
    const double delta = D->delta;
    w->h = h;
    w->s1a = s1a;
    w->s2a = s2a;
    w->s1b = s1b;
    w->s2b = s2b;
    if ((fabs(s1a) < delta && fabs(s2a) < delta) || (fabs(s1b) < delta && fabs(s2b) < delta))
        return -2; /* a vertex on the line */
    crossing(&w->xn, &w->xd, s1a, s2a, s1b, s2b);
    return too_close(w->xn, w->xd, delta) ? -2 : 0;
}

/* The walker's facet: its other edge across ρ1. Returns the facet when σ2 changes sign
 * between the two crossings (the line passes through the facet), -2 when a decision is
 * too close, else moves the walker through that edge into the next facet and returns -3.
 * The entering edge's σ values are reused, so a triangle costs two σ evaluations. */
static ALWAYS_INLINE int walk_step(walker *w, const fsp_clip_poly *P, const fspi_clip_duals *D)
{
    const double delta = D->delta;
    int g = P->he[w->h].next, first = 1, n;
    double s1a = w->s1b, s2a = w->s2b, s1b, s2b = 0, xn, xd;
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
    crossing(&xn, &xd, s1a, s2a, s1b, s2b);
    if (too_close(xn, xd, delta))
        return -2;
    if (positive(w->xn, w->xd) != positive(xn, xd))
        return P->hfacet[w->h];
    /* Into the next facet through the twin of g, which runs from n's origin to g's. */
    w->h = P->he[g].twin;
    w->s1a = s1b;
    w->s2a = s2b;
    w->s1b = s1a;
    w->s2b = s2a;
    w->xn = xn;
    w->xd = xd;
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
    r.xn = w->xn;
    r.xd = w->xd;
    return r;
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
                return walker_set(w, D, h, sv, hsig(D->u2, D->o2, P->he + h), su,
                                  hsig(D->u2, D->o2, P->he + u));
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

/* σ of a point of a fan block. */
static inline double fsig(const double u[3], double o, const fsp_real *x)
{
    return u[0] * x[0] + u[1] * x[1] + u[2] * x[2] - o;
}

/* descend() from the vertex of direction-map cell c, its first round (the vertex's own
 * edges, the usual case: the start lies near the line) read from the cell's fan block. */
static int fan_start(walker *w, const fsp_clip_poly *P, const fspi_clip_duals *D, int c)
{
    const fspi_clip_fan *F = P->fan + c;
    const double sv = fsig(D->u1, D->o1, F->v[0]);
    const int cls = sv >= 0;
    int j;
    for (j = 0; j < F->m; j++) {
        const double su = fsig(D->u1, D->o1, F->v[j + 1]);
        if ((su >= 0) != cls)
            return walker_set(w, D, F->h[j], sv, fsig(D->u2, D->o2, F->v[0]), su,
                              fsig(D->u2, D->o2, F->v[j + 1]));
    }
    return descend(w, P, D, P->cmap[c]);
}

/* The part of the walk before the walk: the rejection tests and the two starts, cells of
 * the direction map. Returns 1 with start[] set, 0 for a certified miss, -1 for a point
 * (the exact path's). */
static int walk_starts(int start[2], const fsp_clip_poly *P, const fsp_clip_line *L)
{
    double q[3], u[3], uu, qu, qq, tm, h2, h, iu;
    int i, r;
    fspi_clip_check_line(L);
    if (fspi_clip_is_point(L))
        return -1;
    /* Two starts: the cells of the direction map where the line meets the bounding
     * sphere of the polyhedron scaled to a unit box (so a long or flat polyhedron is as
     * round as a sphere there), near where it enters and where it leaves the polyhedron
     * when it hits. */
    for (i = 0; i < 3; i++) {
        q[i] = (L->p[i] - P->c[i]) * P->ninv[i];
        u[i] = L->s[i] * P->ninv[i];
    }
    uu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    qu = q[0] * u[0] + q[1] * u[1] + q[2] * u[2];
    qq = q[0] * q[0] + q[1] * q[1] + q[2] * q[2];
    iu = 1 / uu;
    tm = -qu * iu;
    /* The line passes outside that sphere, which holds every vertex (nradius is their
     * largest distance raised by 1e-6, far beyond the rounding of both sides here, which
     * 32u qq bounds): a miss. For a long or flat polyhedron this sphere (an ellipsoid)
     * is far tighter than the bounding sphere and box, and the lines it rejects are those
     * that would walk a whole section to find nothing. It stands in for the bounding
     * sphere test of the other methods (a round polyhedron's is the same sphere); the
     * box test, after it, also rejects segments that end before the polyhedron. */
    if (qq + qu * tm > P->nradius * P->nradius + 32 * FSPI_CLIP_UNIT * qq)
        return 0;
    if (fspi_clip_outside_box(P, L))
        return 0;
    h2 = (P->nradius * P->nradius - (qq + qu * tm)) * iu;
    h = h2 > 0 ? sqrt(h2) : 0;
    for (r = 0; r < 2; r++) {
        double t = r ? tm + h : tm - h, d[3];
        for (i = 0; i < 3; i++)
            d[i] = q[i] + t * u[i];
        start[r] = fspi_clip_cmap_cell(P, d);
    }
    return 1;
}

/* A query under way: its planes, walkers and facets found, so that fspi_clip_walk_batch()
 * can keep several lines' walks in flight, each advanced a step at a time while the
 * memory of the others' next steps is fetched; fsp_clip_walk() runs each walk to its end.
 * phase: the second walk from the second start (Q_TO_EXIT) or the first walker's going
 * on (Q_ON). */
enum { Q_TO_EXIT, Q_ON };

typedef struct query {
    fspi_clip_duals D;
    walker a;        /* the walker under way */
    walker other;    /* the one going the other way from its start */
    walker back;     /* from the first start, the other way: walk_on()'s, when needed */
    int start[2];    /* the direction map's cells */
    int phase, stop, steps, fa, fb;
} query;

/* Starts the walk round the section from a crossing edge w to the facet through which the
 * line enters (entry = 1) or leaves. Facet loops run counter-clockwise seen from outside,
 * so a walker whose edge has σ1 rising (xd > 0) goes round the section counter-clockwise
 * in the plane ρ1 with the frame (s, u2) (u2 = s x u1 / |s|, so s, u2, -u1 are
 * right-handed). On the part of the section with σ2 > 0 that way runs towards smaller t,
 * down to the entry; on the part with σ2 < 0, towards larger t, to the exit. So the
 * walker with xn = x xd > 0 heads for the entry, its twin (xn of the other sign) for the
 * exit, each without a step the wrong way (the facet it finds is checked all the same).
 * The walk ends at the other walker's facet, the last one unexamined. */
static void walk_begin(query *q, const fsp_clip_poly *P, const walker *w, int entry)
{
    if ((w->xn > 0) == entry) {
        q->a = *w;
        q->other = walker_back(w, P);
    } else {
        q->a = walker_back(w, P);
        q->other = *w;
    }
    q->stop = P->hfacet[q->other.h];
    q->steps = 0;
}

/* One step of that walk: the facet the line passes through (>= 0); -1 when the walker has
 * come round to the other one's facet with none (every facet of the section examined: the
 * line misses it); -2 when a decision is too close; -3 when it walks on. */
static ALWAYS_INLINE int walk_next(query *q, const fsp_clip_poly *P)
{
    /* About to enter the facet the other walker would: the last one to examine. */
    const int last = P->hfacet[q->a.h] == q->stop;
    const int r = walk_step(&q->a, P, &q->D);
    if (r >= 0 || r == -2)
        return r;
    if (last || ++q->steps > P->ni)
        return last ? -1 : -2;
    return -3;
}

/* One step of the walker going on to the facet the line passes through other than fa. */
static ALWAYS_INLINE int walk_on_next(query *q, const fsp_clip_poly *P)
{
    const int r = walk_step(&q->a, P, &q->D);
    if (r >= 0 && r != q->fa)
        return r;
    if (r != -3 || ++q->steps > P->ni)
        return -2; /* too close, or fa again: inconsistent */
    return -3;
}

/* The second half: from the second start, the facet where the line leaves. When that
 * start is no help (a vertex near the line lies at one of the two facets, where the walk
 * meets it too) or the walk from it finds the first facet again, the walker from the
 * first start that went the other way goes on to the second. */
static void exit_or_on(query *q, const fsp_clip_poly *P)
{
    walker w;
    if (fan_start(&w, P, &q->D, q->start[1]) == 0) {
        walk_begin(q, P, &w, 0);
        q->phase = Q_TO_EXIT;
    } else {
        q->a = q->back;
        q->steps = 0;
        q->phase = Q_ON;
    }
}

int fsp_clip_walk(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    query q;
    walker w;
    int r;
    assert(res && P);
    r = walk_starts(q.start, P, L);
    if (r <= 0)
        return r < 0 ? fspi_clip_exact_query(res, P, L) : fspi_clip_miss(res);
    /* From the first start, the facet where the line enters. */
    fspi_clip_make_duals(&q.D, P, L);
    r = fan_start(&w, P, &q.D, q.start[0]);
    if (r != 0)
        return r == 1 ? fspi_clip_miss(res) : fspi_clip_exact_query(res, P, L);
    walk_begin(&q, P, &w, 1);
    while ((r = walk_next(&q, P)) == -3)
        continue;
    if (r < 0)
        return r == -1 ? fspi_clip_miss(res) : fspi_clip_exact_query(res, P, L);
    q.fa = r;
    q.back = q.other;
    /* From the second, the facet where it leaves. */
    exit_or_on(&q, P);
    if (q.phase == Q_TO_EXIT) {
        while ((r = walk_next(&q, P)) == -3)
            continue;
        if (r >= 0 && r != q.fa)
            return fspi_clip_dual_finish(res, P, L, q.fa, r);
        q.a = q.back;
        q.steps = 0;
    }
    while ((r = walk_on_next(&q, P)) == -3)
        continue;
    if (r < 0)
        return fspi_clip_exact_query(res, P, L);
    return fspi_clip_dual_finish(res, P, L, q.fa, r);
}

/* The batch, from FSP_CLIP_BATCH_WALK_TURNS facets: GROUP lines at a time, each part of the
 * query for the whole group before the next part (the starts, the entry walks, the exit
 * walks, the ends), the walks of a part a step of each in turn. After a line's step, what
 * it reads next (the next facet's records and their entries in hfacet, the start's fan
 * block, the planes at the end) is fetched while the other lines step, so the cache
 * misses of the walks, each a chain of dependent loads, overlap. Below that size the
 * walk's data stays in the cache, where taking turns only costs (the branches of the turns
 * are not predicted), and the lines are walked one after the other. */
#define GROUP 8

#if defined(__GNUC__)
#define FETCH(p) __builtin_prefetch(p)
#else
#define FETCH(p) ((void)(p))
#endif

static void fetch_fan(const fsp_clip_poly *P, int c)
{
    const char *f = (const char *)(P->fan + c);
    FETCH(f);
    FETCH(f + 64);
    FETCH(f + 128);
    FETCH(f + 192);
}

static void fetch_step(const query *q, const fsp_clip_poly *P)
{
    FETCH(P->he + q->a.h);
    FETCH(P->he + q->a.h + 2);
    FETCH(P->hfacet + q->a.h);
}

/* Lines L[0..n-1], n <= GROUP. */
static size_t walk_group(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                         int n)
{
    query q[GROUP];
    int live[GROUP], k, r, more;
    size_t hits = 0;
    for (k = 0; k < n; k++) { /* the starts */
        r = walk_starts(q[k].start, P, L + k);
        live[k] = r > 0;
        if (r > 0) {
            fetch_fan(P, q[k].start[0]);
            fetch_fan(P, q[k].start[1]);
        } else {
            hits += (size_t)(r < 0 ? fspi_clip_exact_query(res + k, P, L + k)
                                   : fspi_clip_miss(res + k));
        }
    }
    for (k = 0; k < n; k++) { /* from the first start to a crossing edge */
        walker w;
        if (!live[k])
            continue;
        fspi_clip_make_duals(&q[k].D, P, L + k);
        r = fan_start(&w, P, &q[k].D, q[k].start[0]);
        if (r != 0) {
            hits += (size_t)(r == 1 ? fspi_clip_miss(res + k)
                                    : fspi_clip_exact_query(res + k, P, L + k));
            live[k] = 0;
            continue;
        }
        walk_begin(q + k, P, &w, 1);
        fetch_step(q + k, P);
    }
    do { /* the entry walks */
        more = 0;
        for (k = 0; k < n; k++) {
            if (live[k] != 1)
                continue;
            r = walk_next(q + k, P);
            if (r == -3) {
                fetch_step(q + k, P);
                more = 1;
            } else if (r >= 0) {
                q[k].fa = r;
                q[k].back = q[k].other;
                live[k] = 2;
                FETCH(P->pl + 4 * r);
            } else {
                hits += (size_t)(r == -1 ? fspi_clip_miss(res + k)
                                         : fspi_clip_exact_query(res + k, P, L + k));
                live[k] = 0;
            }
        }
    } while (more);
    for (k = 0; k < n; k++) /* from the second start */
        if (live[k] == 2) {
            exit_or_on(q + k, P);
            fetch_step(q + k, P);
        }
    do { /* the exit walks (or the first walker's going on) */
        more = 0;
        for (k = 0; k < n; k++) {
            if (live[k] != 2)
                continue;
            r = q[k].phase == Q_ON ? walk_on_next(q + k, P) : walk_next(q + k, P);
            if (r == -3) {
                fetch_step(q + k, P);
                more = 1;
            } else if (r >= 0 && r != q[k].fa) {
                q[k].fb = r;
                live[k] = 3;
                FETCH(P->pl + 4 * r);
            } else if (q[k].phase != Q_ON) { /* no help from the second start */
                q[k].a = q[k].back;
                q[k].steps = 0;
                q[k].phase = Q_ON;
                fetch_step(q + k, P);
                more = 1;
            } else {
                hits += (size_t)fspi_clip_exact_query(res + k, P, L + k);
                live[k] = 0;
            }
        }
    } while (more);
    for (k = 0; k < n; k++) /* the ends */
        if (live[k] == 3)
            hits += (size_t)fspi_clip_dual_finish(res + k, P, L + k, q[k].fa, q[k].fb);
    return hits;
}

size_t fspi_clip_walk_batch(fsp_clip_result *res, const fsp_clip_poly *P,
                            const fsp_clip_line *L, size_t n)
{
    size_t i, hits = 0;
    if (P->nf < FSP_CLIP_BATCH_WALK_TURNS) {
        for (i = 0; i < n; i++)
            hits += (size_t)fsp_clip_walk(res + i, P, L + i);
        return hits;
    }
    for (i = 0; i < n; i += GROUP)
        hits += walk_group(res + i, P, L + i, n - i < GROUP ? (int)(n - i) : GROUP);
    return hits;
}
