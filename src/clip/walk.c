/* src/clip/walk.c — fsp_clip_walk: from a start the direction map gives, a walk over facet
 * adjacency to the facet where the line enters, and from a second start to the one where
 * it leaves, each step proved by error bounds.
 *
 * The idea. The line p + t s meets the plane of a facet f that faces it (b_f = n_f · s < 0)
 * at t_f = a_f / b_f, a_f = d_f - n_f · p. The point x_f there lies in the facet exactly
 * when it lies inside the planes of f's neighbours across its edges (a convex facet is
 * the part of its plane inside those); then x_f is on the surface, and the line, facing f,
 * enters there: t_in = t_f. If x_f lies outside the plane of a neighbour g that also faces
 * the line, the line crosses g's plane later (t_g > t_f): the walk moves to g, and since
 * t_f only grows it ends. If x_f lies outside a neighbour that faces away (b_g > 0), the
 * line has left g's half-space before t_f, while it enters the polyhedron no earlier than
 * t_f (t_in is the largest t of the facing planes): it misses. The exit is the same walk
 * with the signs turned. A walk reads the planes of a facet's neighbours and their
 * neighbour lists only (wpl, wstart, wadj and the flat marks wflat: 51 bytes a triangle,
 * facets in Morton order),
 * not the vertices. */
#include "clip_int.h"

#define UNIT FSPI_CLIP_UNIT

/* A line's constants for the walk: p, s, and the error bounds of a = d - n · p (ea) and
 * b = n · s (eb) for any unit plane, with amax >= |a| and s1 >= |b| for every plane. */
typedef struct wline {
    double p[3], s[3], ea, eb, amax, s1;
} wline;

static void wline_set(wline *w, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    const double p1 = fabs(L->p[0]) + fabs(L->p[1]) + fabs(L->p[2]);
    int i;
    for (i = 0; i < 3; i++) {
        w->p[i] = L->p[i];
        w->s[i] = L->s[i];
    }
    w->s1 = fabs(L->s[0]) + fabs(L->s[1]) + fabs(L->s[2]);
    w->ea = 8 * UNIT * (P->dmax + p1);
    w->eb = 8 * UNIT * w->s1;
    w->amax = P->dmax + p1 + w->ea;
}

/* a and b of walk facet f. */
static inline void plane_ab(double *a, double *b, const fsp_clip_poly *P, const wline *w, int f)
{
    const fsp_real *n = P->wpl + 4 * f;
    *a = n[3] - (n[0] * w->p[0] + n[1] * w->p[1] + n[2] * w->p[2]);
    *b = n[0] * w->s[0] + n[1] * w->s[1] + n[2] * w->s[2];
}

/* From a facet that does not face the way the walk needs (dir * b_f <= eb: dir = -1 for
 * the entry, +1 for the exit), to one that does: up the function dir b_g / h_g, h_g the
 * distance of g's plane from the centroid. Those values are the products of dir s with
 * the vertices n_g / h_g of the polar polyhedron, whose edges are the facets' adjacency,
 * so a linear function has no local maximum on them but the largest: each step goes up.
 * Returns the facet, -2 when stuck (too close to call, or a step limit). */
static int turn_to(const fsp_clip_poly *P, const wline *w, int f, double dir)
{
    int steps;
    for (steps = 0; steps <= P->nf; steps++) {
        const fsp_real *n = P->wpl + 4 * f;
        double b = n[0] * w->s[0] + n[1] * w->s[1] + n[2] * w->s[2], best, bn;
        int k, next = -1;
        if (dir * b > w->eb)
            return f;
        best = dir * b / (n[3] - (n[0] * P->g[0] + n[1] * P->g[1] + n[2] * P->g[2]));
        for (k = P->wstart[f]; k < P->wstart[f + 1]; k++) {
            const int g = P->wadj[k];
            const fsp_real *m = P->wpl + 4 * g;
            bn = dir * (m[0] * w->s[0] + m[1] * w->s[1] + m[2] * w->s[2]) /
                 (m[3] - (m[0] * P->g[0] + m[1] * P->g[1] + m[2] * P->g[2]));
            if (bn > best) {
                best = bn;
                next = g;
            }
        }
        if (next < 0)
            return -2;
        f = next;
    }
    return -2;
}

/* The walk from facet f to the facet where the line enters (dir = -1) or leaves (+1).
 * Returns that facet with its a and b, -1 for a proved miss, -2 when a decision is too
 * close to call (the line passes within the rounding of an edge, a plane nearly parallel
 * to it, or the step limit), -3 when it is too close at a flat edge (wflat: two facets in
 * one plane, where the plane tests cannot tell the edge, whatever the line). */
static int walk_to(double *af_out, double *bf_out, const fsp_clip_poly *P, const wline *w,
                   int f, double dir)
{
    int steps, from = -1;
    double af, bf;
    f = turn_to(P, w, f, dir);
    if (f < 0)
        return -2;
    plane_ab(&af, &bf, P, w, f);
    for (steps = 0; steps <= P->nf; steps++) {
        /* x_f inside neighbour g: dir (a_g b_f - a_f b_g) = |b_f| (a_g - t_f b_g) >= 0, the
         * second factor x_f's distance from g's plane. Its rounding, with |a_g| <= amax
         * and |b_g| <= s1, is below the first four terms of err; the fifth asks x_f to lie
         * farther than the polyhedron's margin delta from g's plane (from the facet's
         * edge), since the loops' adjacency holds for the planes only up to how far the
         * vertices lie off them (the margin of the vertex-based methods). */
        const double abf = fabs(bf), aaf = fabs(af);
        const double err = 1.01 * ((abf + w->s1) * w->ea + (w->amax + aaf) * w->eb +
                                   2 * UNIT * (w->amax * abf + aaf * w->s1) +
                                   2 * w->ea * w->eb) +
                           P->delta * abf + 64 * DBL_MIN;
        int k, unsure = 0, flat = 0, next = -1;
        double an = 0, bn = 0;
        for (k = P->wstart[f]; k < P->wstart[f + 1]; k++) {
            const int g = P->wadj[k];
            double ag, bg, e;
            if (g == from)
                continue; /* inside: the walk came from g, so t_f beyond t_g */
            plane_ab(&ag, &bg, P, w, g);
            e = dir * (ag * bf - af * bg);
            if (e > err)
                continue; /* inside g */
            if (e >= -err) {
                unsure = 1; /* on g's plane, within the rounding */
                flat |= P->wflat[k];
                continue;
            }
            if (dir * bg < -w->eb)
                return -1; /* outside a neighbour facing the other way: a miss */
            if (dir * bg <= w->eb)
                return -2; /* outside a neighbour nearly parallel to the line */
            next = g;
            an = ag;
            bn = bg;
            break;
        }
        if (next < 0) {
            if (unsure)
                return flat ? -3 : -2;
            *af_out = af;
            *bf_out = bf;
            return f;
        }
        from = f;
        f = next;
        af = an;
        bf = bn;
    }
    return -2;
}

int fspi_clip_walk_exit(const fsp_clip_poly *P, const double p[3], const double s[3], int f)
{
    fsp_clip_line L;
    wline w;
    double a, b;
    int i;
    for (i = 0; i < 3; i++) {
        L.p[i] = p[i];
        L.s[i] = s[i];
    }
    L.t0 = -INFINITY;
    L.t1 = INFINITY;
    wline_set(&w, P, &L);
    f = walk_to(&a, &b, P, &w, f, 1);
    return f >= 0 ? f : -1;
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
     * that would walk far to find nothing. It stands in for the bounding sphere test of
     * the other methods (a round polyhedron's is the same sphere). The box test, after
     * it, rejects segments that end before the polyhedron; a whole line is left to the
     * walk, which proves a miss as well (round polyhedra lie in the box as tightly as in
     * the sphere, and the box's six divisions cost more than the walk of the few lines
     * that pass one and not the other). */
    if (qq + qu * tm > P->nradius * P->nradius + 32 * FSPI_CLIP_UNIT * qq)
        return 0;
    if ((L->t0 > -INFINITY || L->t1 < INFINITY) && fspi_clip_outside_box(P, L))
        return 0;
    h2 = (P->nradius * P->nradius - (qq + qu * tm)) * iu;
    h = h2 > 0 ? sqrt(h2) : 0;
    for (r = 0; r < 2; r++) {
        double t = r ? tm + h : tm - h, d[3];
        for (i = 0; i < 3; i++)
            d[i] = q[i] + t * u[i];
        start[r] = P->cmap[fspi_clip_cmap_cell(P, d)];
    }
    return 1;
}

/* The walk after walk_starts() returned r with the starts start[]. */
static int walk_query(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                      int r, const int start[2])
{
    int fa, fb;
    double aa, ba, ab, bb;
    wline w;
    fspi_clip_qbounds q;
    if (r <= 0)
        return r < 0 ? fspi_clip_exact_query(res, P, L) : fspi_clip_miss(res);
    wline_set(&w, P, L);
    fa = walk_to(&aa, &ba, P, &w, start[0], -1);
    if (fa == -1)
        return fspi_clip_miss(res);
    if (fa < 0)
        return fa == -3 ? fsp_clip_cyrus_beck_simd(res, P, L) : fspi_clip_exact_query(res, P, L);
    fb = walk_to(&ab, &bb, P, &w, start[1], 1);
    if (fb < 0) /* a miss after an entry would contradict it: too close as well */
        return fb == -3 ? fsp_clip_cyrus_beck_simd(res, P, L) : fspi_clip_exact_query(res, P, L);
    fspi_clip_make_bounds(&q, P, L);
    return fspi_clip_finish_b(res, P, L, &q, aa / ba, P->wid[fa], fabs(ba), ab / bb, P->wid[fb],
                              fabs(bb));
}

int fsp_clip_walk(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    int start[2], r;
    assert(res && P);
    if (P->flat_many) /* see fsp_clip_poly.flat_many */
        return fsp_clip_cyrus_beck_simd(res, P, L);
    r = walk_starts(start, P, L);
    return walk_query(res, P, L, r, start);
}

#if defined(__GNUC__)
#define FETCH(p) __builtin_prefetch(p)
#else
#define FETCH(p) ((void)(p))
#endif

/* The batch, from FSP_CLIP_BATCH_WALK_AHEAD facets: a pipeline over the lines, so the walk
 * of line i finds what it reads in the cache. The starts of line i + AHEAD are found and
 * their facets' planes and neighbour counts fetched; the neighbour lists of line
 * i + AHEAD / 2, read now from the cache, and the neighbours' planes of line
 * i + AHEAD / 4 are fetched; then line i is walked. */
#define AHEAD 8

static void fetch_start(const fsp_clip_poly *P, int f)
{
    FETCH(P->wpl + 4 * f);
    FETCH(P->wstart + f);
}

static void fetch_list(const fsp_clip_poly *P, int f)
{
    FETCH(P->wadj + P->wstart[f]);
}

static void fetch_near(const fsp_clip_poly *P, int f)
{
    int k;
    for (k = P->wstart[f]; k < P->wstart[f + 1]; k++)
        FETCH(P->wpl + 4 * P->wadj[k]);
}

typedef struct pending {
    int r, start[2];
} pending;

size_t fspi_clip_walk_batch(fsp_clip_result *res, const fsp_clip_poly *P,
                            const fsp_clip_line *L, size_t n)
{
    pending q[AHEAD];
    size_t i, hits = 0;
    if (P->nf < FSP_CLIP_BATCH_WALK_AHEAD || P->flat_many) {
        for (i = 0; i < n; i++)
            hits += (size_t)fsp_clip_walk(res + i, P, L + i);
        return hits;
    }
    for (i = 0; i < n && i < AHEAD; i++)
        q[i].r = walk_starts(q[i].start, P, L + i);
    for (i = 0; i < n; i++) {
        const pending now = q[i % AHEAD];
        pending *a = q + (i + AHEAD / 2) % AHEAD, *b = q + (i + AHEAD / 4) % AHEAD;
        if (i + AHEAD < n) {
            pending *z = q + i % AHEAD;
            z->r = walk_starts(z->start, P, L + i + AHEAD);
            if (z->r > 0) {
                fetch_start(P, z->start[0]);
                fetch_start(P, z->start[1]);
            }
        }
        if (i + AHEAD / 2 < n && a->r > 0) {
            fetch_list(P, a->start[0]);
            fetch_list(P, a->start[1]);
        }
        if (i + AHEAD / 4 < n && b->r > 0) {
            fetch_near(P, b->start[0]);
            fetch_near(P, b->start[1]);
        }
        hits += (size_t)walk_query(res + i, P, L + i, now.r, now.start);
    }
    return hits;
}
