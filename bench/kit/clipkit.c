/* bench/kit/clipkit.c — what clipbench and tests/test_clip.c share (see clipkit.h). */
#include <assert.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libqhull_r/qhull_ra.h"

#include "clipkit.h"

/* ------------------------------------------------------------------ random numbers */


uint64_t kit_next(kit_rng *r)
{
    uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

double kit_uniform(kit_rng *r, double lo, double hi)
{
    return lo + (hi - lo) * ((double)(kit_next(r) >> 11) * (1.0 / 9007199254740992.0));
}

void kit_sphere(kit_rng *r, double out[3])
{
    double n;
    do {
        out[0] = kit_uniform(r, -1, 1);
        out[1] = kit_uniform(r, -1, 1);
        out[2] = kit_uniform(r, -1, 1);
        n = out[0] * out[0] + out[1] * out[1] + out[2] * out[2];
    } while (n > 1 || n < 1e-6);
    n = sqrt(n);
    out[0] /= n;
    out[1] /= n;
    out[2] /= n;
}

/* ---------------------------------------------------------------------- polyhedra */


void kit_free(kit_poly *k)
{
    free(k->v);
    free(k->fstart);
    free(k->fv);
    free(k->planes);
    free(k->work);
    free(k->scratch);
    memset(k, 0, sizeof *k);
}

/* Builds the clipping data of k with the options desc (NULL: the defaults); returns the
 * result of fsp_clip_build. */
fsp_result kit_build_desc(kit_poly *k, const fsp_clip_desc *desc, fsp_diag *diag)
{
    fsp_polyhedron p;
    size_t ws = fsp_clip_workspace_size(k->nv, k->nf, k->fstart[k->nf]);
    fsp_result r;
    free(k->work);
    free(k->scratch);
    k->scratch = NULL;
    k->clip = NULL;
    k->work = malloc(ws);
    if (!k->work)
        abort();
    p.vertices = k->v;
    p.nvertices = k->nv;
    p.facet_start = k->fstart;
    p.facet_vertices = k->fv;
    p.nfacets = k->nf;
    p.planes = k->planes;
    r = fsp_clip_build(&k->clip, &p, desc, k->work, ws, diag);
    if (r == FSP_OK) {
        k->scratch = malloc(fsp_clip_scratch_size(k->clip));
        if (!k->scratch)
            abort();
    }
    return r;
}

/* kit_build_desc() with the defaults. */
int kit_simd_name(const char *name)
{
    static const char *const names[] = { "auto", "portable", "avx2", "avx512" };
    int k;
    for (k = 0; k < 4; k++)
        if (strcmp(name, names[k]) == 0)
            return k;
    return -1;
}

int kit_simd_env(void)
{
    const char *v = getenv("FSP_CLIP_SIMD");
    return v && *v ? kit_simd_name(v) : FSP_CLIP_SIMD_AUTO;
}

fsp_result kit_build(kit_poly *k, fsp_diag *diag)
{
    fsp_clip_desc desc;
    int simd = kit_simd_env();
    memset(&desc, 0, sizeof desc);
    if (simd < 0) {
        fprintf(stderr, "clipkit: FSP_CLIP_SIMD='%s' is not auto, portable, avx2 or avx512\n",
                getenv("FSP_CLIP_SIMD"));
        abort();
    }
    desc.simd = (fsp_clip_simd)simd;
    return kit_build_desc(k, &desc, diag);
}

/* The convex hull of n points by qhull (reentrant). `triangulate`: option Qt, so every
 * facet is a triangle; otherwise qhull's default merging of coplanar facets gives
 * polygons. Facet loops are oriented to agree with qhull's outward normal. Returns 0. */
int kit_hull(kit_poly *k, const double *pts, int n, int triangulate)
{
    qhT qh_qh;
    qhT *qh = &qh_qh;
    facetT *facet;
    vertexT *vertex, **vertexp;
    int curlong, totlong, exitcode, nf = 0, ni = 0, *map, i;
    coordT *copy = malloc(sizeof(coordT) * 3 * (size_t)n);
    char opts[64];
    memset(k, 0, sizeof *k);
    for (i = 0; i < 3 * n; i++)
        copy[i] = pts[i];
    snprintf(opts, sizeof opts, "qhull%s", triangulate ? " Qt" : "");
    qh_zero(qh, stderr);
    exitcode = qh_new_qhull(qh, 3, n, copy, 0, opts, NULL, stderr);
    if (exitcode) {
        qh_freeqhull(qh, !qh_ALL);
        qh_memfreeshort(qh, &curlong, &totlong);
        free(copy);
        return -1;
    }
    FORALLfacets {
        setT *vs = qh_facet3vertex(qh, facet);
        nf++;
        ni += qh_setsize(qh, vs);
        qh_settempfree(qh, &vs);
    }
    map = malloc(sizeof(int) * (size_t)n);
    for (i = 0; i < n; i++)
        map[i] = -1;
    k->v = malloc(sizeof(double) * 3 * (size_t)n);
    k->fstart = malloc(sizeof(int) * ((size_t)nf + 1));
    k->fv = malloc(sizeof(int) * (size_t)ni);
    k->planes = malloc(sizeof(double) * 4 * (size_t)nf);
    k->nv = 0;
    k->nf = 0;
    ni = 0;
    FORALLfacets {
        setT *vs = qh_facet3vertex(qh, facet);
        int first = ni, m, a;
        double nw[3] = { 0, 0, 0 };
        k->fstart[k->nf] = ni;
        FOREACHvertex_(vs) {
            int id = qh_pointid(qh, vertex->point);
            if (map[id] < 0) {
                map[id] = k->nv;
                memcpy(k->v + 3 * k->nv, pts + 3 * id, 3 * sizeof(double));
                k->nv++;
            }
            k->fv[ni++] = map[id];
        }
        qh_settempfree(qh, &vs);
        m = ni - first;
        for (a = 0; a < m; a++) {
            const double *p = k->v + 3 * k->fv[first + a];
            const double *q = k->v + 3 * k->fv[first + (a + 1) % m];
            nw[0] += (p[1] - q[1]) * (p[2] + q[2]);
            nw[1] += (p[2] - q[2]) * (p[0] + q[0]);
            nw[2] += (p[0] - q[0]) * (p[1] + q[1]);
        }
        if (nw[0] * facet->normal[0] + nw[1] * facet->normal[1] + nw[2] * facet->normal[2] < 0)
            for (a = 0; a < m / 2; a++) {
                int t = k->fv[first + a];
                k->fv[first + a] = k->fv[first + m - 1 - a];
                k->fv[first + m - 1 - a] = t;
            }
        for (a = 0; a < 3; a++)
            k->planes[4 * k->nf + a] = facet->normal[a];
        k->planes[4 * k->nf + 3] = -facet->offset;
        k->nf++;
    }
    k->fstart[k->nf] = ni;
    free(map);
    qh_freeqhull(qh, !qh_ALL);
    qh_memfreeshort(qh, &curlong, &totlong);
    free(copy);
    return 0;
}

/* The hull of n = facets / 2 + 2 random points of the unit sphere scaled by (ax, ay, az),
 * triangulated: `facets` = 2n - 4 facets (facets even, >= 4). */
static int kit_family_scaled(kit_poly *k, int facets, uint64_t seed, double ax, double ay,
                             double az)
{
    int n = facets / 2 + 2, i, r;
    double *pts = malloc(sizeof(double) * 3 * (size_t)n);
    kit_rng rng;
    rng.s = seed;
    for (i = 0; i < n; i++) {
        kit_sphere(&rng, pts + 3 * i);
        pts[3 * i] *= ax;
        pts[3 * i + 1] *= ay;
        pts[3 * i + 2] *= az;
    }
    r = kit_hull(k, pts, n, 1);
    free(pts);
    return r;
}

/* Family T: the hull of random points on the unit sphere, triangulated, with `facets` =
 * 2n - 4 facets (facets even, >= 4). */
int kit_family_t(kit_poly *k, int facets, uint64_t seed)
{
    return kit_family_scaled(k, facets, seed, 1, 1, 1);
}

/* Family E: family T stretched into an elongated ellipsoid, axes 1.4 x 0.35 x 0.35: the
 * walk's starts, where the line meets the bounding sphere, lie farther from where it
 * meets the surface. */
int kit_family_e(kit_poly *k, int facets, uint64_t seed)
{
    return kit_family_scaled(k, facets, seed, 1.4, 0.35, 0.35);
}

/* Family S: the polar dual of a family-T hull of `facets` points about its vertex
 * centroid: `facets` facets, every vertex of degree three. */
int kit_family_s(kit_poly *k, int facets, uint64_t seed)
{
    kit_poly t;
    double c[3] = { 0, 0, 0 }, *pts;
    int i, j, r;
    kit_rng rng;
    rng.s = seed;
    pts = malloc(sizeof(double) * 3 * (size_t)facets);
    for (i = 0; i < facets; i++)
        kit_sphere(&rng, pts + 3 * i);
    r = kit_hull(&t, pts, facets, 1);
    free(pts);
    if (r)
        return r;
    for (i = 0; i < t.nv; i++)
        for (j = 0; j < 3; j++)
            c[j] += t.v[3 * i + j] / t.nv;
    pts = malloc(sizeof(double) * 3 * (size_t)t.nf);
    for (i = 0; i < t.nf; i++) {
        const double *q = t.planes + 4 * i;
        double h = q[3] - (q[0] * c[0] + q[1] * c[1] + q[2] * c[2]);
        for (j = 0; j < 3; j++)
            pts[3 * i + j] = c[j] + q[j] / h;
    }
    r = kit_hull(k, pts, t.nf, 0);
    free(pts);
    kit_free(&t);
    return r;
}

/* ------------------------------------------------------------------- the oracle */

#define BN_LIMBS 80
typedef struct bn {
    int neg, n;            /* n limbs used, magnitude little-endian */
    uint32_t d[BN_LIMBS];
} bn;

static void bn_norm(bn *r)
{
    while (r->n > 0 && r->d[r->n - 1] == 0)
        r->n--;
    if (r->n == 0)
        r->neg = 0;
}

/* r = x * 2^K, which must be an integer. */
static void bn_from(bn *r, double x, int K)
{
    int e, sh;
    uint64_t m;
    memset(r, 0, sizeof *r);
    if (x == 0)
        return;
    m = (uint64_t)ldexp(frexp(fabs(x), &e), 53);
    sh = e - 53 + K;
    if (sh < 0 || sh / 32 + 3 > BN_LIMBS) {
        fprintf(stderr, "clipkit: oracle exponent range exceeded\n");
        abort();
    }
    r->neg = x < 0;
    {
        /* m << sh, limb by limb (m has 53 bits) */
        int w = sh / 32, b = sh % 32;
        r->d[w] = (uint32_t)((m << b) & 0xffffffffu);
        r->d[w + 1] = (uint32_t)((b ? m >> (32 - b) : m >> 32) & 0xffffffffu);
        r->d[w + 2] = (uint32_t)(b ? m >> (64 - b) : 0);
        r->n = w + 3;
    }
    bn_norm(r);
}

static int bn_cmpmag(const bn *a, const bn *b)
{
    int i;
    if (a->n != b->n)
        return a->n < b->n ? -1 : 1;
    for (i = a->n - 1; i >= 0; i--)
        if (a->d[i] != b->d[i])
            return a->d[i] < b->d[i] ? -1 : 1;
    return 0;
}

static void bn_add(bn *r, const bn *a, const bn *b)
{
    bn out;
    int i;
    memset(&out, 0, sizeof out);
    if (a->neg == b->neg) {
        uint64_t carry = 0;
        int n = a->n > b->n ? a->n : b->n;
        assert(n < BN_LIMBS);
        for (i = 0; i < n; i++) {
            uint64_t s = carry + (i < a->n ? a->d[i] : 0) + (i < b->n ? b->d[i] : 0);
            out.d[i] = (uint32_t)s;
            carry = s >> 32;
        }
        out.d[n] = (uint32_t)carry;
        out.n = n + 1;
        out.neg = a->neg;
    } else {
        const bn *big = a, *small = b;
        int64_t borrow = 0;
        if (bn_cmpmag(a, b) < 0) {
            big = b;
            small = a;
        }
        for (i = 0; i < big->n; i++) {
            int64_t s = (int64_t)big->d[i] - (i < small->n ? small->d[i] : 0) - borrow;
            borrow = s < 0;
            out.d[i] = (uint32_t)(s + (borrow << 32));
        }
        out.n = big->n;
        out.neg = big->neg;
    }
    bn_norm(&out);
    *r = out;
}

static void bn_mul(bn *r, const bn *a, const bn *b)
{
    bn out;
    int i, j;
    memset(&out, 0, sizeof out);
    if (a->n == 0 || b->n == 0) {
        *r = out;
        return;
    }
    if (a->n + b->n > BN_LIMBS) {
        fprintf(stderr, "clipkit: oracle number too large\n");
        abort();
    }
    for (i = 0; i < a->n; i++) {
        uint64_t carry = 0;
        for (j = 0; j < b->n; j++) {
            uint64_t t = (uint64_t)a->d[i] * b->d[j] + out.d[i + j] + carry;
            out.d[i + j] = (uint32_t)t;
            carry = t >> 32;
        }
        out.d[i + b->n] = (uint32_t)carry;
    }
    out.n = a->n + b->n;
    out.neg = a->neg != b->neg;
    bn_norm(&out);
    *r = out;
}

static int bn_sign(const bn *a)
{
    return a->n == 0 ? 0 : a->neg ? -1 : 1;
}

static void bn_neg(bn *a)
{
    if (a->n)
        a->neg = !a->neg;
}

static int kit_shift_of(double x)
{
    int e;
    if (x == 0 || !isfinite(x))
        return -100000;
    frexp(x, &e);
    return 53 - e;
}

/* Exact a = d - n·p and b = n·s at scale 2^(2K). */
static void kit_exact_ab(bn *A, bn *B, const double *q, const fsp_clip_line *L, int K)
{
    bn x, y, z;
    int i;
    bn_from(A, q[3], 2 * K);
    memset(B, 0, sizeof *B);
    for (i = 0; i < 3; i++) {
        bn_from(&x, q[i], K);
        bn_from(&y, L->p[i], K);
        bn_mul(&z, &x, &y);
        bn_neg(&z);
        bn_add(A, A, &z);
        bn_from(&y, L->s[i], K);
        bn_mul(&z, &x, &y);
        bn_add(B, B, &z);
    }
}

/* sign(A1/B1 - A2/B2) */
static int kit_frac_cmp(const bn *A1, const bn *B1, const bn *A2, const bn *B2)
{
    bn x, y;
    bn_mul(&x, A1, B2);
    bn_mul(&y, A2, B1);
    bn_neg(&y);
    bn_add(&x, &x, &y);
    return bn_sign(&x) * bn_sign(B1) * bn_sign(B2);
}

/* sign(A/B - t): A, B at scale 2^(2K), t finite. */
static int kit_frac_vs(const bn *A, const bn *B, double t, int K)
{
    bn x, y, sh;
    bn_from(&sh, 1.0, K);
    bn_mul(&x, A, &sh);
    bn_from(&y, t, K);
    bn_mul(&y, &y, B);
    bn_neg(&y);
    bn_add(&x, &x, &y);
    return bn_sign(&x) * bn_sign(B);
}

static long double bn_to_ld(const bn *a)
{
    long double v = 0;
    int i;
    for (i = a->n - 1; i >= 0 && i >= a->n - 4; i--)
        v += ldexpl((long double)a->d[i], 32 * i);
    return a->neg ? -v : v;
}

/* The exact decision: Cyrus–Beck over big integers. */
static int kit_oracle_exact(fsp_clip_result *res, const fsp_clip_poly *P,
                            const fsp_clip_line *L)
{
    int nf = fsp_clip_facets(P), j, K = 0, je = -1, jx = -1, lo_t0, hi_t1, i;
    bn A, B, Ae, Be, Ax, Bx;
    double q[4];
    long double te = 0, tx = 0, ee = 0, ex = 0;
    long double s1 = fabsl((long double)L->s[0]) + fabsl((long double)L->s[1]) +
                     fabsl((long double)L->s[2]);
    long double p1 = fabsl((long double)L->p[0]) + fabsl((long double)L->p[1]) +
                     fabsl((long double)L->p[2]);
    for (j = 0; j < nf; j++) {
        fsp_clip_plane(q, P, j);
        for (i = 0; i < 4; i++)
            if (kit_shift_of(q[i]) > K)
                K = kit_shift_of(q[i]);
    }
    for (i = 0; i < 3; i++) {
        if (kit_shift_of(L->p[i]) > K)
            K = kit_shift_of(L->p[i]);
        if (kit_shift_of(L->s[i]) > K)
            K = kit_shift_of(L->s[i]);
    }
    if (kit_shift_of(L->t0) > K)
        K = kit_shift_of(L->t0);
    if (kit_shift_of(L->t1) > K)
        K = kit_shift_of(L->t1);
    for (j = 0; j < nf; j++) {
        long double a, b, t, err;
        fsp_clip_plane(q, P, j);
        /* A long double filter skips the big integers for planes that clearly lose. */
        a = (long double)q[3] - ((long double)q[0] * L->p[0] + (long double)q[1] * L->p[1] +
                                 (long double)q[2] * L->p[2]);
        b = (long double)q[0] * L->s[0] + (long double)q[1] * L->s[1] +
            (long double)q[2] * L->s[2];
        t = a / b;
        err = fabsl(b) > 1e-12L * s1 ? 1e-16L * (1 + p1 + fabsl(t) * s1) / fabsl(b) : INFINITY;
        if (b < 0 && je >= 0 && t + err < te - ee)
            continue;
        if (b > 0 && jx >= 0 && t - err > tx + ex)
            continue;
        kit_exact_ab(&A, &B, q, L, K);
        if (bn_sign(&B) == 0) {
            if (bn_sign(&A) < 0)
                goto missed;
        } else if (bn_sign(&B) < 0) {
            if (je < 0 || kit_frac_cmp(&A, &B, &Ae, &Be) > 0) {
                je = j;
                Ae = A;
                Be = B;
                te = t;
                ee = err;
            }
        } else if (jx < 0 || kit_frac_cmp(&A, &B, &Ax, &Bx) < 0) {
            jx = j;
            Ax = A;
            Bx = B;
            tx = t;
            ex = err;
        }
    }
    if (je < 0 && jx < 0) { /* s = 0: the point p is inside */
        res->hit = 1;
        res->t_in = L->t0;
        res->t_out = L->t1;
        res->facet_in = res->facet_out = -1;
        return 1;
    }
    lo_t0 = isfinite(L->t0) && kit_frac_vs(&Ae, &Be, L->t0, K) <= 0;
    hi_t1 = isfinite(L->t1) && kit_frac_vs(&Ax, &Bx, L->t1, K) >= 0;
    if (lo_t0 && hi_t1) {
        if (L->t0 > L->t1)
            goto missed;
    } else if (lo_t0) {
        if (kit_frac_vs(&Ax, &Bx, L->t0, K) < 0)
            goto missed;
    } else if (hi_t1) {
        if (kit_frac_vs(&Ae, &Be, L->t1, K) > 0)
            goto missed;
    } else if (kit_frac_cmp(&Ae, &Be, &Ax, &Bx) > 0) {
        goto missed;
    }
    res->hit = 1;
    res->t_in = lo_t0 ? L->t0 : (double)(bn_to_ld(&Ae) / bn_to_ld(&Be));
    res->facet_in = lo_t0 ? -1 : je;
    res->t_out = hi_t1 ? L->t1 : (double)(bn_to_ld(&Ax) / bn_to_ld(&Bx));
    res->facet_out = hi_t1 ? -1 : jx;
    if (res->t_out < res->t_in)
        res->t_out = res->t_in;
    return 1;
missed:
    res->hit = 0;
    res->t_in = res->t_out = 0;
    res->facet_in = res->facet_out = -1;
    return 0;
}

long kit_oracle_exact_calls;

/* The oracle: long double Cyrus–Beck, exact where the decision is close. */
int kit_oracle(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    int nf = fsp_clip_facets(P), j, je = -1, jx = -1;
    long double te = -INFINITY, tx = INFINITY, lo, hi, T;
    long double s1 = fabsl((long double)L->s[0]) + fabsl((long double)L->s[1]) +
                     fabsl((long double)L->s[2]);
    long double p1 = fabsl((long double)L->p[0]) + fabsl((long double)L->p[1]) +
                     fabsl((long double)L->p[2]);
    double q[4];
    if (s1 == 0)
        goto exact;
    T = (p1 + 4) / s1;
    for (j = 0; j < nf; j++) {
        long double a, b;
        fsp_clip_plane(q, P, j);
        a = (long double)q[3] - ((long double)q[0] * L->p[0] + (long double)q[1] * L->p[1] +
                                 (long double)q[2] * L->p[2]);
        b = (long double)q[0] * L->s[0] + (long double)q[1] * L->s[1] +
            (long double)q[2] * L->s[2];
        if (fabsl(b) < 1e-7L * s1 && fabsl(a) < 1e-4L * (1 + p1))
            goto exact;
        if (b < 0) {
            if (a / b > te) {
                te = a / b;
                je = j;
            }
        } else if (b > 0) {
            if (a / b < tx) {
                tx = a / b;
                jx = j;
            }
        } else if (a < 0) {
            goto missed;
        }
    }
    lo = te > L->t0 ? te : L->t0;
    hi = tx < L->t1 ? tx : L->t1;
    if (fabsl(hi - lo) < 1e-11L * (1 + T) || je < 0 || jx < 0)
        goto exact;
    if (hi < lo)
        goto missed;
    res->hit = 1;
    res->t_in = (double)lo;
    res->t_out = (double)hi;
    res->facet_in = te > L->t0 ? je : -1;
    res->facet_out = tx < L->t1 ? jx : -1;
    return 1;
missed:
    res->hit = 0;
    res->t_in = res->t_out = 0;
    res->facet_in = res->facet_out = -1;
    return 0;
exact:
    kit_oracle_exact_calls++;
    return kit_oracle_exact(res, P, L);
}

/* 0 when `got` agrees with the oracle's `want`: the same hit; t_in, t_out within 1e-9
 * relative (to max(1, |t|)); and each facet a witness: its plane meets the line within the
 * same tolerance of the parameter, entering (n·s < 0) for facet_in and leaving for
 * facet_out; -1 only where the parameter is the segment end t0 / t1. */
int kit_mismatch(const fsp_clip_result *got, const fsp_clip_result *want,
                 const fsp_clip_poly *P, const fsp_clip_line *L)
{
    double q[4];
    int side;
    if (got->hit != want->hit)
        return 1;
    if (!got->hit)
        return got->facet_in != -1 || got->facet_out != -1;
    for (side = 0; side < 2; side++) {
        double t = side ? got->t_out : got->t_in, w = side ? want->t_out : want->t_in;
        double tol = 1e-9 * fmax(1.0, fabs(w));
        int f = side ? got->facet_out : got->facet_in;
        if (!(fabs(t - w) <= tol))
            return 2;
        if (f == -1) {
            if (!(fabs((side ? L->t1 : L->t0) - w) <= tol))
                return 3;
        } else {
            long double a, b, scale;
            if (f < 0 || f >= fsp_clip_facets(P))
                return 4;
            fsp_clip_plane(q, P, f);
            b = (long double)q[0] * L->s[0] + (long double)q[1] * L->s[1] +
                (long double)q[2] * L->s[2];
            a = (long double)q[3] - ((long double)q[0] * L->p[0] + (long double)q[1] * L->p[1] +
                                     (long double)q[2] * L->p[2]);
            if (side ? !(b > 0) : !(b < 0))
                return 5;
            /* the point at w lies on the facet's plane (to the tolerance, in length) */
            scale = 1 + fabsl((long double)L->p[0]) + fabsl((long double)L->p[1]) +
                    fabsl((long double)L->p[2]) +
                    fabsl((long double)w) * (fabsl((long double)L->s[0]) +
                                             fabsl((long double)L->s[1]) +
                                             fabsl((long double)L->s[2]));
            if (!(fabsl(a - (long double)w * b) <= 1e-9L * scale))
                return 6;
        }
    }
    return 0;
}

/* ------------------------------------------------------------------- line sets */


/* A random line through two uniform points p, q of the cube [-1.5, 1.5]^3 (about 60 % of
 * them hit the unit-sphere families), s = q - p; with `segments`, the segment pq
 * (t0 = 0, t1 = 1). */
void kit_random_line(fsp_clip_line *L, kit_rng *r, int segments)
{
    int i;
    do {
        for (i = 0; i < 3; i++) {
            L->p[i] = kit_uniform(r, -1.5, 1.5);
            L->s[i] = kit_uniform(r, -1.5, 1.5) - L->p[i];
        }
    } while (L->s[0] == 0 && L->s[1] == 0 && L->s[2] == 0);
    L->t0 = segments ? 0 : -INFINITY;
    L->t1 = segments ? 1 : INFINITY;
}

/* Fills n lines with the hit mix asked for (by rejection against the oracle). */
void kit_lines(fsp_clip_line *out, int n, const fsp_clip_poly *P, kit_rng *r,
               kit_hits hits, int segments)
{
    int i;
    for (i = 0; i < n; i++) {
        fsp_clip_result res;
        int tries = 0;
        do {
            kit_random_line(&out[i], r, segments);
            if (hits == KIT_MIXED)
                break;
            kit_oracle(&res, P, &out[i]);
        } while ((hits == KIT_ALL) != (res.hit != 0) && ++tries < 1000);
    }
}

/* The degenerate set: lines through vertices, along edges, inside facet planes, tangent
 * at vertices and edge points, zero-length and huge segments. Writes up to n lines and
 * returns how many. Uses the polyhedron's own vertex coordinates and stored planes. */
int kit_degenerate_lines(fsp_clip_line *out, int n, const kit_poly *K, kit_rng *r)
{
    int i = 0;
    while (i < n) {
        fsp_clip_line *L = &out[i];
        int f = (int)(kit_next(r) % (uint64_t)K->nf), k0 = K->fstart[f], m = K->fstart[f + 1] - k0;
        int ca = (int)(kit_next(r) % (uint64_t)m), cb = (ca + 1) % m, cc = (ca + 2) % m;
        const double *va = K->v + 3 * K->fv[k0 + ca], *vb = K->v + 3 * K->fv[k0 + cb];
        const double *vc = K->v + 3 * K->fv[k0 + cc];
        double q[4], rnd[3];
        int kind = i % 9, j;
        fsp_clip_plane(q, K->clip, f);
        kit_sphere(r, rnd);
        L->t0 = -INFINITY;
        L->t1 = INFINITY;
        switch (kind) {
        case 0: /* through a vertex, any direction */
            memcpy(L->p, va, sizeof L->p);
            memcpy(L->s, rnd, sizeof L->s);
            break;
        case 1: /* along an edge */
            memcpy(L->p, va, sizeof L->p);
            for (j = 0; j < 3; j++)
                L->s[j] = vb[j] - va[j];
            break;
        case 2: /* inside a facet's plane: through a vertex, parallel to another edge */
            memcpy(L->p, va, sizeof L->p);
            for (j = 0; j < 3; j++)
                L->s[j] = vc[j] - vb[j];
            break;
        case 3: /* tangent at a vertex: in the facet's plane, any direction there */
            memcpy(L->p, va, sizeof L->p);
            L->s[0] = q[1] * rnd[2] - q[2] * rnd[1];
            L->s[1] = q[2] * rnd[0] - q[0] * rnd[2];
            L->s[2] = q[0] * rnd[1] - q[1] * rnd[0];
            break;
        case 4: /* tangent at an edge's midpoint, across the edge in the facet's plane */
            for (j = 0; j < 3; j++)
                L->p[j] = 0.5 * (va[j] + vb[j]);
            L->s[0] = q[1] * (vb[2] - va[2]) - q[2] * (vb[1] - va[1]);
            L->s[1] = q[2] * (vb[0] - va[0]) - q[0] * (vb[2] - va[2]);
            L->s[2] = q[0] * (vb[1] - va[1]) - q[1] * (vb[0] - va[0]);
            break;
        case 5: /* a zero-length segment on a vertex */
            memcpy(L->p, va, sizeof L->p);
            memcpy(L->s, rnd, sizeof L->s);
            L->t0 = L->t1 = 0;
            break;
        case 6: /* a zero-length segment anywhere */
            kit_random_line(L, r, 1);
            L->t1 = L->t0;
            break;
        case 7: /* a huge segment */
            kit_random_line(L, r, 0);
            L->t0 = -1e15;
            L->t1 = 1e15;
            break;
        default: /* a segment that ends exactly on a vertex, from outside or inside */
            for (j = 0; j < 3; j++)
                L->p[j] = va[j] - rnd[j];
            memcpy(L->s, rnd, sizeof L->s);
            L->t0 = kit_next(r) & 1 ? -1 : 0.25;
            L->t1 = 1;
            break;
        }
        if (L->s[0] == 0 && L->s[1] == 0 && L->s[2] == 0 && kind != 5)
            continue;
        i++;
    }
    return n;
}
