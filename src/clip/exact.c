/* src/clip/exact.c — the exact path: Cyrus–Beck whose decisions are settled over
 * floating-point expansions (Shewchuk's two-sum and two-product) where the double
 * arithmetic's error bound cannot. Every method hands it the queries too close to call. */
#include <string.h>

#include "clip_int.h"

#define BETA FSPI_CLIP_BETA
#define UNIT FSPI_CLIP_UNIT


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

int fspi_clip_miss(fsp_clip_result *res)
{
    res->hit = 0;
    res->t_in = res->t_out = 0;
    res->facet_in = res->facet_out = -1;
    return 0;
}

/* Cyrus–Beck with exact decisions. Each plane is first judged in double with an error
 * bound; only signs and comparisons too close for the bound are settled with expansions,
 * and the final decisions (entry against exit, t0 and t1) always are. */
int fspi_clip_exact_query(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L)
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
                return fspi_clip_miss(res);
            if (a > ea)
                continue;
            if (exp_sign(cur.a, cur.na) < 0)
                return fspi_clip_miss(res);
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
            return fspi_clip_miss(res);
    } else if (lo_is_t0) {
        if (exact_vs(&ext, L->t0) < 0)
            return fspi_clip_miss(res);
    } else if (hi_is_t1) {
        if (exact_vs(&ent, L->t1) > 0)
            return fspi_clip_miss(res);
    } else if (exact_cmp(&ent, &ext) > 0) {
        return fspi_clip_miss(res);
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
    return fspi_clip_exact_query(res, P, L);
}
