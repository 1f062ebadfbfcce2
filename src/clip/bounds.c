/* src/clip/bounds.c — the floating-point error bounds with which the fast methods certify
 * an answer (or hand the query to the exact path), the common end of every method, and the
 * bounding sphere and box tests. */

#include "clip_int.h"

#define BETA FSPI_CLIP_BETA
#define UNIT FSPI_CLIP_UNIT

void fspi_clip_make_bounds(fspi_clip_qbounds *q, const fsp_clip_poly *P, const fsp_clip_line *L)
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

/* The parameter t of a plane with |n · s| = b is accurate to 1e-12 (else the exact path
 * recomputes it). */
static int accurate_b(const fsp_clip_poly *P, const fsp_clip_line *L, double b, double t)
{
    double s1 = fabs(L->s[0]) + fabs(L->s[1]) + fabs(L->s[2]);
    double p1 = fabs(L->p[0]) + fabs(L->p[1]) + fabs(L->p[2]);
    double at = fabs(t);
    return 2 * (8 * UNIT * (P->dmax + p1) + at * 8 * UNIT * s1) + 2 * UNIT * at * b <=
           1e-12 * (at > 1 ? at : 1) * b; /* not fmax(): a call into libm */
}

/* The same for plane j. */
static int accurate(const fsp_clip_poly *P, const fsp_clip_line *L, int j, double t)
{
    const fsp_real *n = P->pl + 4 * j;
    return accurate_b(P, L, fabs(n[0] * L->s[0] + n[1] * L->s[1] + n[2] * L->s[2]), t);
}

/* fspi_clip_finish(), with |b| of the two planes given (be, bx) or, when b is NULL, taken
 * from the planes. */
static int finish_b(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                    const fspi_clip_qbounds *q, double te, int je, double tx, int jx,
                    const double *b)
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
        return fspi_clip_exact_query(res, P, L);
    if (hi - lo > q->gap) {
        /* A hit: its parameters must be accurate too (a grazing entry is not). */
        if (b ? (flo >= 0 && !accurate_b(P, L, b[0], lo)) || (fhi >= 0 && !accurate_b(P, L, b[1], hi))
              : (flo >= 0 && !accurate(P, L, flo, lo)) || (fhi >= 0 && !accurate(P, L, fhi, hi)))
            return fspi_clip_exact_query(res, P, L);
        res->hit = 1;
        res->t_in = lo;
        res->t_out = hi;
        res->facet_in = flo;
        res->facet_out = fhi;
        return 1;
    }
    if (lo - hi > q->gap)
        return fspi_clip_miss(res);
    return fspi_clip_exact_query(res, P, L);
}

int fspi_clip_finish(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                     const fspi_clip_qbounds *q, double te, int je, double tx, int jx)
{
    return finish_b(res, P, L, q, te, je, tx, jx, NULL);
}

int fspi_clip_finish_b(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                       const fspi_clip_qbounds *q, double te, int je, double be, double tx,
                       int jx, double bx)
{
    const double b[2] = { be, bx };
    return finish_b(res, P, L, q, te, je, tx, jx, b);
}

/* Certified miss when the query stays outside the bounding box: the slab test, with the
 * box widened (at build, and by 1e-9 |p|_1 here) far beyond the rounding of the test. */
int fspi_clip_outside_box(const fsp_clip_poly *P, const fsp_clip_line *L)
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
