/* src/clip/simd_x86.c — the AVX2 and AVX-512 paths of fsp_clip_cyrus_beck_simd, and the
 * CPU checks. Built only for x86-64 with GCC or Clang (and not with -DFSP_NO_AVX2); the
 * functions are compiled for their instruction sets by target attributes, so the library
 * runs on any x86-64 and takes a path only where the CPU has it. */
#include "clip_int.h"

#define BETA FSPI_CLIP_BETA
#define UNIT FSPI_CLIP_UNIT

#if FSPI_CLIP_X86
#include <immintrin.h>

__attribute__((target("avx2,fma"))) int fspi_clip_cb_avx2(fsp_clip_result *res,
                                                           const fsp_clip_poly *P,
                                                           const fsp_clip_line *L,
                                                           const fspi_clip_qbounds *q)
{
    const __m256d px = _mm256_set1_pd(L->p[0]), py = _mm256_set1_pd(L->p[1]),
                  pz = _mm256_set1_pd(L->p[2]);
    const __m256d sx = _mm256_set1_pd(L->s[0]), sy = _mm256_set1_pd(L->s[1]),
                  sz = _mm256_set1_pd(L->s[2]);
    const __m256d bth = _mm256_set1_pd(q->bth), ath = _mm256_set1_pd(q->ath);
    const __m256d gap = _mm256_set1_pd(q->gap), zero = _mm256_setzero_pd();
    const __m256d absmask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
    const __m256d four = _mm256_set1_pd(4.0);
    const __m256d t1g = _mm256_set1_pd(L->t1 + q->gap), t0g = _mm256_set1_pd(L->t0 - q->gap);
    __m256d ae = _mm256_set1_pd(1), be = _mm256_set1_pd(-0.0), ax = ae, bx = zero;
    __m256d je = _mm256_set1_pd(-1), jx = je, idx = _mm256_set_pd(3, 2, 1, 0);
    __m256d bad = zero, par = zero;
    double e4[4], x4[4], ie[4], ix[4];
    int j, k, be_ = 0, bx_ = 0;
    for (j = 0; j < P->nf4; j += 4) {
        __m256d nx = _mm256_load_pd(P->nx + j), ny = _mm256_load_pd(P->ny + j);
        __m256d nz = _mm256_load_pd(P->nz + j), nd = _mm256_load_pd(P->nd + j);
        __m256d a = _mm256_sub_pd(nd, _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(nx, px),
                                                                  _mm256_mul_pd(ny, py)),
                                                    _mm256_mul_pd(nz, pz)));
        __m256d b = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(nx, sx), _mm256_mul_pd(ny, sy)),
                                  _mm256_mul_pd(nz, sz));
        __m256d ent = _mm256_and_pd(_mm256_cmp_pd(b, zero, _CMP_LT_OQ),
                                    _mm256_cmp_pd(_mm256_mul_pd(a, be), _mm256_mul_pd(ae, b),
                                                  _CMP_GT_OQ));
        __m256d ext = _mm256_and_pd(_mm256_cmp_pd(b, zero, _CMP_GT_OQ),
                                    _mm256_cmp_pd(_mm256_mul_pd(a, bx), _mm256_mul_pd(ax, b),
                                                  _CMP_LT_OQ));
        __m256d m;
        ae = _mm256_blendv_pd(ae, a, ent);
        be = _mm256_blendv_pd(be, b, ent);
        je = _mm256_blendv_pd(je, idx, ent);
        ax = _mm256_blendv_pd(ax, a, ext);
        bx = _mm256_blendv_pd(bx, b, ext);
        jx = _mm256_blendv_pd(jx, idx, ext);
        bad = _mm256_or_pd(bad, _mm256_and_pd(
                                    _mm256_cmp_pd(_mm256_and_pd(b, absmask), bth, _CMP_LT_OQ),
                                    _mm256_cmp_pd(_mm256_and_pd(a, absmask), ath, _CMP_LT_OQ)));
        par = _mm256_or_pd(par, _mm256_and_pd(_mm256_cmp_pd(b, zero, _CMP_EQ_OQ),
                                              _mm256_cmp_pd(a, zero, _CMP_LT_OQ)));
        idx = _mm256_add_pd(idx, four);
        /* Early exit: within a lane the entry passed the exit, or left [t0, t1]. */
        m = _mm256_cmp_pd(_mm256_sub_pd(_mm256_mul_pd(ae, bx), _mm256_mul_pd(ax, be)),
                          _mm256_mul_pd(gap, _mm256_mul_pd(be, bx)), _CMP_LT_OQ);
        m = _mm256_or_pd(m, _mm256_cmp_pd(ae, _mm256_mul_pd(t1g, be), _CMP_LT_OQ));
        m = _mm256_or_pd(m, _mm256_cmp_pd(ax, _mm256_mul_pd(t0g, bx), _CMP_LT_OQ));
        if (_mm256_movemask_pd(_mm256_or_pd(_mm256_or_pd(m, par), bad))) {
            if (_mm256_movemask_pd(bad))
                return fspi_clip_exact_query(res, P, L);
            return fspi_clip_miss(res);
        }
    }
    _mm256_storeu_pd(e4, _mm256_div_pd(ae, be));
    _mm256_storeu_pd(x4, _mm256_div_pd(ax, bx));
    _mm256_storeu_pd(ie, je);
    _mm256_storeu_pd(ix, jx);
    for (k = 1; k < 4; k++) {
        if (e4[k] > e4[be_])
            be_ = k;
        if (x4[k] < x4[bx_])
            bx_ = k;
    }
    return fspi_clip_finish(res, P, L, q, e4[be_], (int)ie[be_], x4[bx_], (int)ix[bx_]);
}

/* The AVX-512 path: one pass over every plane, eight at a time, without a branch, then
 * one certificate. Each plane's t = a/b is divided out (eight lanes a division); the sign
 * bit of b (not b < 0: b may be -0) makes the plane an entry or an exit, so a parallel
 * plane lands where it belongs (a/b = -inf entry or +inf exit: no constraint; +inf entry
 * or -inf exit: outside). The planes too close to call (|b| < bth and |a| < ath, as in
 * every method) are collected in one mask. At the end the decision is fspi_clip_finish()'s: the
 * interval longer than gap is a hit, shorter than -gap a miss, and a hit needs its two
 * deciding parameters accurate; anything else goes to fspi_clip_exact_query(). fspi_clip_make_bounds() is
 * inline and has no division: fsp_clip_build precomputed ath and the gap times |s|_1 as
 * linear functions of |p|_1.
 * Up to 16 planes (the workspace pads the planes to 16 at least) the two blocks stay in
 * registers and the best entry is found after the pass, as the first lane of either block
 * whose t equals the maximum; above, lanes keep their best entry and exit and the plane.
 * No early exit, and the bounding-sphere test only above SPHERE_N facets: below, the
 * whole pass costs less than a mispredicted branch on them. */
#define SPHERE_N 64


/* What the passes need of the line: p and s, the thresholds, cb512_accurate()'s ea2 and
 * eb2, |s|_1 and the gap times |s|_1. */
typedef struct cb512_line {
    __m512d px, py, pz, sx, sy, sz, bth, ath, ea2, eb2;
    double s1, gaps;
} cb512_line;

/* The line's constants, or 0 when it is a point (the exact path takes those). */
__attribute__((target("avx512f"), always_inline)) static inline int
cb512_setup(cb512_line *C, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    /* check_line() and is_point() on p, s, t0, t1 as one vector of eight. */
    const __m512d line = _mm512_loadu_pd(L->p);
    const __mmask8 finite = _mm512_mask_cmp_pd_mask(0x3f, _mm512_abs_pd(line),
                                                    _mm512_set1_pd(DBL_MAX), _CMP_LE_OQ);
    const __mmask8 szero = _mm512_mask_cmp_pd_mask(0x38, line, _mm512_setzero_pd(), _CMP_EQ_OQ);
    const double p1 = fabs(L->p[0]) + fabs(L->p[1]) + fabs(L->p[2]);
    const double c = 1.0 / (1e-12 - 2 * UNIT); /* 1 / cb512_accurate()'s c */
    assert(finite == 0x3f && L->t0 <= L->t1);
    (void)finite;
    C->s1 = fabs(L->s[0]) + fabs(L->s[1]) + fabs(L->s[2]);
    C->ea2 = _mm512_set1_pd(2 * c * 8 * UNIT * (P->dmax + p1));
    C->eb2 = _mm512_set1_pd(2 * c * 8 * UNIT * C->s1);
    C->gaps = P->gap0 + P->gap1 * p1 + 64 * DBL_MIN * C->s1;
    C->px = _mm512_set1_pd(L->p[0]);
    C->py = _mm512_set1_pd(L->p[1]);
    C->pz = _mm512_set1_pd(L->p[2]);
    C->sx = _mm512_set1_pd(L->s[0]);
    C->sy = _mm512_set1_pd(L->s[1]);
    C->sz = _mm512_set1_pd(L->s[2]);
    C->bth = _mm512_set1_pd(BETA * C->s1);
    C->ath = _mm512_set1_pd(P->ath0 + P->ath1 * p1);
    return szero != 0x38;
}

/* One block of eight planes from j: a = d - n . p and b = n . s, and t = a / b returned;
 * *neg: the lanes with the sign bit of b set; *bad gains the lanes too close to call. */
__attribute__((target("avx512f"), always_inline)) static inline __m512d
cb512_block(__m512d *b, __mmask8 *neg, __mmask8 *bad, const fsp_clip_poly *P,
            const cb512_line *C, int j)
{
    const __m512d nx = _mm512_load_pd(P->nx + j), ny = _mm512_load_pd(P->ny + j);
    const __m512d nz = _mm512_load_pd(P->nz + j), nd = _mm512_load_pd(P->nd + j);
    const __m512d a = _mm512_sub_pd(
        nd, _mm512_fmadd_pd(nz, C->pz, _mm512_fmadd_pd(ny, C->py, _mm512_mul_pd(nx, C->px))));
    *b = _mm512_fmadd_pd(nz, C->sz, _mm512_fmadd_pd(ny, C->sy, _mm512_mul_pd(nx, C->sx)));
    *neg = _mm512_test_epi64_mask(_mm512_castpd_si512(*b),
                                  _mm512_set1_epi64((long long)0x8000000000000000ULL));
    *bad |= _mm512_mask_cmp_pd_mask(_mm512_cmp_pd_mask(_mm512_abs_pd(*b), C->bth, _CMP_LT_OQ),
                                    _mm512_abs_pd(a), C->ath, _CMP_LT_OQ);
    return _mm512_div_pd(a, *b);
}

/* The lanes where 2 (ea + |t| eb) <= c max(1, |t|) |b| with c = 1e-12 - 2u: accurate()
 * for every lane at once, a little stronger than its 2 (ea + |t| eb) + 2u |t| |b| <=
 * 1e-12 max(1, |t|) |b|. ea2 = 2 ea / c and eb2 = 2 eb / c. */
__attribute__((target("avx512f"), always_inline)) static inline __mmask8
cb512_accurate(__m512d t, __m512d b, __m512d ea2, __m512d eb2)
{
    __m512d at = _mm512_abs_pd(t);
    return _mm512_cmp_pd_mask(_mm512_fmadd_pd(at, eb2, ea2),
                              _mm512_mul_pd(_mm512_max_pd(at, _mm512_set1_pd(1.0)),
                                            _mm512_abs_pd(b)),
                              _CMP_LE_OQ);
}

/* The maximum (minimum) of the eight lanes, in every lane. */
__attribute__((target("avx512f"), always_inline)) static inline __m512d cb512_allmax(__m512d v)
{
    v = _mm512_max_pd(v, _mm512_shuffle_f64x2(v, v, 0x4e));
    v = _mm512_max_pd(v, _mm512_shuffle_f64x2(v, v, 0xb1));
    return _mm512_max_pd(v, _mm512_permute_pd(v, 0x55));
}

__attribute__((target("avx512f"), always_inline)) static inline __m512d cb512_allmin(__m512d v)
{
    v = _mm512_min_pd(v, _mm512_shuffle_f64x2(v, v, 0x4e));
    v = _mm512_min_pd(v, _mm512_shuffle_f64x2(v, v, 0xb1));
    return _mm512_min_pd(v, _mm512_permute_pd(v, 0x55));
}

/* finish() for the passes, without a branch on the hit: it is unpredictable, and a
 * mispredicted branch at the end of the pass would cost the latency of the whole pass.
 * The tests are paired SSE comparisons whose sign masks are combined as bits (the
 * compiler turns comparisons of doubles into jumps and flag moves). A miss is sure when
 * the interval is shorter than -gap (an infinite best entry or exit there is a plane the
 * line runs parallel to, outside); a hit needs finite parameters, accurate ones where a
 * plane decides them (acc_e, acc_x). Returns the hit, or -1 for the exact path. */
__attribute__((always_inline)) static inline int
cbx_finish(fsp_clip_result *res, const fsp_clip_line *L, double s1, double gaps, double e,
           double x, int fe, int fx, int acc_e, int acc_x, int bad)
{
    const __m128d ev = _mm_set1_pd(e), xv = _mm_set1_pd(x);
    const __m128d t0v = _mm_set1_pd(L->t0), t1v = _mm_set1_pd(L->t1);
    const __m128d lov = _mm_max_sd(t0v, ev), hiv = _mm_min_sd(t1v, xv);
    /* The interval's length times |s|_1 against the gap times |s|_1. */
    const __m128d ds = _mm_mul_sd(_mm_sub_sd(hiv, lov), _mm_set1_pd(s1));
    const __m128d sgn = _mm_set_pd(-0.0, 0.0);
    /* bit 0: the hit; bit 1: the miss. */
    const int hm = _mm_movemask_pd(
        _mm_cmpgt_pd(_mm_xor_pd(_mm_unpacklo_pd(ds, ds), sgn), _mm_set1_pd(gaps)));
    /* bits 0, 1: e and x finite (e > -inf, -x > -inf). */
    const int fin = _mm_movemask_pd(
        _mm_cmpgt_pd(_mm_xor_pd(_mm_unpacklo_pd(ev, xv), sgn), _mm_set1_pd(-INFINITY)));
    /* bits 0, 1: t0 >= e (the query starts inside), x >= t1 (it ends inside). */
    const int in = _mm_movemask_pd(_mm_cmpge_pd(_mm_unpacklo_pd(t0v, xv),
                                                _mm_unpacklo_pd(ev, t1v)));
    const int hit = hm & 1, acc = in | acc_e | acc_x << 1;
    const __m128d hmask = _mm_castsi128_pd(_mm_set1_epi64x(-(long long)hit));
    if (bad || !((hm >> 1) | (hit & (fin == 3) & (acc == 3))))
        return -1;
    res->hit = hit;
    _mm_store_sd(&res->t_in, _mm_and_pd(lov, hmask));
    _mm_store_sd(&res->t_out, _mm_and_pd(hiv, hmask));
    res->facet_in = fe | -(in & 1) | (hit - 1);
    res->facet_out = fx | -(in >> 1) | (hit - 1);
    return hit;
}

/* At most 16 planes. */
__attribute__((target("avx512f"), noinline)) static int
cb512_small(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    cb512_line C;
    __m512d b0, b1, t0, t1, te, tx;
    __mmask8 n0, n1, bad = 0;
    __mmask16 me, mx, ok;
    if (!cb512_setup(&C, P, L))
        return -1;
    t0 = cb512_block(&b0, &n0, &bad, P, &C, 0);
    t1 = cb512_block(&b1, &n1, &bad, P, &C, 8);
    te = _mm512_mask_mov_pd(_mm512_set1_pd(-INFINITY), n0, t0);
    te = cb512_allmax(_mm512_mask_max_pd(te, n1, te, t1));
    tx = _mm512_mask_mov_pd(_mm512_set1_pd(INFINITY), (__mmask8)~n0, t0);
    tx = cb512_allmin(_mm512_mask_min_pd(tx, (__mmask8)~n1, tx, t1));
    /* The lanes at the best entry (exit), and whether their parameters are accurate. */
    me = _mm512_kunpackb(_mm512_mask_cmp_pd_mask(n1, t1, te, _CMP_EQ_OQ),
                         _mm512_mask_cmp_pd_mask(n0, t0, te, _CMP_EQ_OQ));
    mx = _mm512_kunpackb(_mm512_mask_cmp_pd_mask((__mmask8)~n1, t1, tx, _CMP_EQ_OQ),
                         _mm512_mask_cmp_pd_mask((__mmask8)~n0, t0, tx, _CMP_EQ_OQ));
    ok = _mm512_kunpackb(cb512_accurate(t1, b1, C.ea2, C.eb2),
                         cb512_accurate(t0, b0, C.ea2, C.eb2));
    /* No lane matches only when one is NaN (too close to call): any plane will do then. */
    return cbx_finish(res, L, C.s1, C.gaps, _mm512_cvtsd_f64(te), _mm512_cvtsd_f64(tx),
                        __builtin_ctz((unsigned)me | 0x8000u),
                        __builtin_ctz((unsigned)mx | 0x8000u),
                        _mm512_kortestz(_mm512_kandn(ok, me), _mm512_kandn(ok, me)),
                        _mm512_kortestz(_mm512_kandn(ok, mx), _mm512_kandn(ok, mx)), bad);
}

/* Any number of planes. */
__attribute__((target("avx512f"), noinline)) static int
cb512_large(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    cb512_line C;
    __m512d te = _mm512_set1_pd(-INFINITY), tx = _mm512_set1_pd(INFINITY);
    __m512d je = _mm512_setzero_pd(), jx = je, be = je, bx = je;
    __m512d idx = _mm512_set_pd(7, 6, 5, 4, 3, 2, 1, 0), E, X;
    __mmask8 bad = 0, me, mx;
    int j;
    if (!cb512_setup(&C, P, L))
        return -1;
    if (P->nf > SPHERE_N && fspi_clip_outside_sphere(P, L))
        return fspi_clip_miss(res);
    for (j = 0; j < P->nf8; j += 8) {
        __m512d b;
        __mmask8 neg, ge, lx;
        __m512d t = cb512_block(&b, &neg, &bad, P, &C, j);
        ge = _mm512_mask_cmp_pd_mask(neg, t, te, _CMP_GT_OQ);
        lx = _mm512_mask_cmp_pd_mask((__mmask8)~neg, t, tx, _CMP_LT_OQ);
        te = _mm512_mask_mov_pd(te, ge, t);
        je = _mm512_mask_mov_pd(je, ge, idx);
        be = _mm512_mask_mov_pd(be, ge, b);
        tx = _mm512_mask_mov_pd(tx, lx, t);
        jx = _mm512_mask_mov_pd(jx, lx, idx);
        bx = _mm512_mask_mov_pd(bx, lx, b);
        idx = _mm512_add_pd(idx, _mm512_set1_pd(8.0));
    }
    /* The lanes holding the best entry (exit), and whether their parameters are
     * accurate; the first one's plane moved to lane 0 (there is one: no lane is NaN). */
    E = cb512_allmax(te);
    X = cb512_allmin(tx);
    me = _mm512_cmp_pd_mask(te, E, _CMP_EQ_OQ);
    mx = _mm512_cmp_pd_mask(tx, X, _CMP_EQ_OQ);
    return cbx_finish(
        res, L, C.s1, C.gaps, _mm512_cvtsd_f64(E), _mm512_cvtsd_f64(X),
        (int)_mm512_cvtsd_f64(_mm512_permutexvar_pd(
            _mm512_set1_epi64(__builtin_ctz((unsigned)me | 128u)), je)),
        (int)_mm512_cvtsd_f64(_mm512_permutexvar_pd(
            _mm512_set1_epi64(__builtin_ctz((unsigned)mx | 128u)), jx)),
        (me & ~cb512_accurate(te, be, C.ea2, C.eb2)) == 0,
        (mx & ~cb512_accurate(tx, bx, C.ea2, C.eb2)) == 0, bad);
}

/* The AVX2 path at up to 16 planes: cb512_small() in four blocks of four. No mask
 * registers: the sign bit of b is blendv's mask, and the lanes of the four blocks are the
 * bits of movemask. */
/* cb512_setup() for the AVX2 path: the line's constants, or 0 when it is a point. r is
 * ath / bth: a plane is too close to call where max(r |b|, |a|) < ath. */
typedef struct cb256_line {
    __m256d px, py, pz, sx, sy, sz, ath, r;
    double s1, gaps, ea2, eb2;
} cb256_line;

__attribute__((target("avx2,fma"), always_inline)) static inline int
cb256_setup(cb256_line *C, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    const double p1 = fabs(L->p[0]) + fabs(L->p[1]) + fabs(L->p[2]);
    const double c = 1.0 / (1e-12 - 2 * UNIT), ath = P->ath0 + P->ath1 * p1;
    /* check_line() on p, s, t0, t1 as two vectors of four. */
    const __m256d mag = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
    const __m256d big = _mm256_set1_pd(DBL_MAX);
    const int finite =
        _mm256_movemask_pd(_mm256_cmp_pd(_mm256_and_pd(_mm256_loadu_pd(L->p), mag), big,
                                         _CMP_LE_OQ)) |
        _mm256_movemask_pd(_mm256_cmp_pd(_mm256_and_pd(_mm256_loadu_pd(L->s + 1), mag), big,
                                         _CMP_LE_OQ)) << 4;
    assert((finite & 0x3f) == 0x3f && L->t0 <= L->t1);
    (void)finite;
    C->s1 = fabs(L->s[0]) + fabs(L->s[1]) + fabs(L->s[2]);
    C->ea2 = 2 * c * 8 * UNIT * (P->dmax + p1);
    C->eb2 = 2 * c * 8 * UNIT * C->s1;
    C->gaps = P->gap0 + P->gap1 * p1 + 64 * DBL_MIN * C->s1;
    C->px = _mm256_set1_pd(L->p[0]);
    C->py = _mm256_set1_pd(L->p[1]);
    C->pz = _mm256_set1_pd(L->p[2]);
    C->sx = _mm256_set1_pd(L->s[0]);
    C->sy = _mm256_set1_pd(L->s[1]);
    C->sz = _mm256_set1_pd(L->s[2]);
    C->ath = _mm256_set1_pd(ath);
    /* s1 = 0 (a point) makes r infinite; the caller hands points to the exact path. */
    C->r = _mm256_set1_pd(ath / (BETA * C->s1) * (1 - 1e-9)); /* rounds toward "near" */
    return C->s1 != 0;
}

/* blendv: new where the sign bit of m is set, else old. In assembly, since GCC rewrites
 * the intrinsic as a comparison of m with zero, one more instruction a blend (as
 * batch_div.h's blend256). */
__attribute__((target("avx2,fma"), always_inline)) static inline __m256d
cb256_blend(__m256d old, __m256d new_, __m256d m)
{
    __m256d r;
    __asm__("vblendvpd %3, %2, %1, %0" : "=x"(r) : "x"(old), "x"(new_), "x"(m));
    return r;
}

/* One block of four planes from j into the entries *e (t = a / b where the sign bit of b
 * is set, else -inf) and exits *x (t elsewhere, else +inf); b stored at bs; *near takes
 * the minimum of max(r |b|, |a|) (below ath: a plane too close to call). */
__attribute__((target("avx2,fma"), always_inline)) static inline void
cb256_block(__m256d *e, __m256d *x, __m256d *near, double *bs, const fsp_clip_poly *P,
            const cb256_line *C, int j)
{
    const __m256d mag = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
    const __m256d nx = _mm256_load_pd(P->nx + j), ny = _mm256_load_pd(P->ny + j);
    const __m256d nz = _mm256_load_pd(P->nz + j), nd = _mm256_load_pd(P->nd + j);
    /* a as across_avx2() makes it (batch_across.h): one operation fewer than cb512_block()'s */
    const __m256d a =
        _mm256_fnmadd_pd(nz, C->pz, _mm256_fnmadd_pd(ny, C->py, _mm256_fnmadd_pd(nx, C->px, nd)));
    const __m256d b =
        _mm256_fmadd_pd(nz, C->sz, _mm256_fmadd_pd(ny, C->sy, _mm256_mul_pd(nx, C->sx)));
    const __m256d t = _mm256_div_pd(a, b);
    _mm256_store_pd(bs + j, b);
    *near = _mm256_min_pd(*near, _mm256_max_pd(_mm256_mul_pd(_mm256_and_pd(b, mag), C->r),
                                               _mm256_and_pd(a, mag)));
    *e = cb256_blend(_mm256_set1_pd(-INFINITY), t, b);
    *x = cb256_blend(t, _mm256_set1_pd(INFINITY), b);
}

__attribute__((target("avx2,fma"), always_inline)) static inline __m256d cb256_allmax(__m256d v)
{
    v = _mm256_max_pd(v, _mm256_permute2f128_pd(v, v, 1));
    return _mm256_max_pd(v, _mm256_permute_pd(v, 5));
}

__attribute__((target("avx2,fma"), always_inline)) static inline __m256d cb256_allmin(__m256d v)
{
    v = _mm256_min_pd(v, _mm256_permute2f128_pd(v, v, 1));
    return _mm256_min_pd(v, _mm256_permute_pd(v, 5));
}

/* The lanes of v equal to m, as a movemask. */
__attribute__((target("avx2,fma"), always_inline)) static inline unsigned cb256_eq(__m256d v,
                                                                                  __m256d m)
{
    return (unsigned)_mm256_movemask_pd(_mm256_cmp_pd(v, m, _CMP_EQ_OQ));
}

/* At most 16 planes: the four blocks' entries and exits, the maximum entry and minimum
 * exit, the first plane at each (a finite te is no exit's -inf, a finite tx no entry's
 * +inf; when one is infinite the answer is a miss or the exact path's, whatever plane is
 * named), whether that plane's parameter is accurate (fspi_clip_finish() asks it of the
 * one plane too; cb512_accurate()'s test), and cbx_finish(). Returns -1 for the exact
 * path. */
__attribute__((target("avx2,fma"), always_inline)) static inline int
cb256_small(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    cb256_line C;
    __m256d e0, e1, e2, e3, x0, x1, x2, x3, te, tx, near = _mm256_set1_pd(INFINITY);
    double bs[16] __attribute__((aligned(32)));
    unsigned me, mx;
    int fe, fx, acc;
    __m128d ex, aex;
    if (!cb256_setup(&C, P, L))
        return -1;
    cb256_block(&e0, &x0, &near, bs, P, &C, 0);
    cb256_block(&e1, &x1, &near, bs, P, &C, 4);
    cb256_block(&e2, &x2, &near, bs, P, &C, 8);
    cb256_block(&e3, &x3, &near, bs, P, &C, 12);
    te = cb256_allmax(_mm256_max_pd(_mm256_max_pd(e0, e1), _mm256_max_pd(e2, e3)));
    tx = cb256_allmin(_mm256_min_pd(_mm256_min_pd(x0, x1), _mm256_min_pd(x2, x3)));
    me = cb256_eq(e0, te) | cb256_eq(e1, te) << 4 | cb256_eq(e2, te) << 8 | cb256_eq(e3, te) << 12;
    mx = cb256_eq(x0, tx) | cb256_eq(x1, tx) << 4 | cb256_eq(x2, tx) << 8 | cb256_eq(x3, tx) << 12;
    /* No lane matches only when one is NaN (too close to call): any plane will do then. */
    fe = __builtin_ctz(me | 0x8000u);
    fx = __builtin_ctz(mx | 0x8000u);
    /* both planes' accuracy tests in one vector: fma(|t|, eb2, ea2) <= max(|t|, 1) |b| */
    ex = _mm_unpacklo_pd(_mm256_castpd256_pd128(te), _mm256_castpd256_pd128(tx));
    aex = _mm_and_pd(ex, _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL)));
    acc = _mm_movemask_pd(_mm_cmple_pd(
        _mm_fmadd_pd(aex, _mm_set1_pd(C.eb2), _mm_set1_pd(C.ea2)),
        _mm_mul_pd(_mm_max_pd(aex, _mm_set1_pd(1.0)),
                   _mm_and_pd(_mm_set_pd(bs[fx], bs[fe]),
                              _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL))))));
    return cbx_finish(res, L, C.s1, C.gaps, _mm_cvtsd_f64(ex), _mm_cvtsd_f64(_mm_unpackhi_pd(ex, ex)),
                      fe, fx, acc & 1, acc >> 1,
                      _mm256_movemask_pd(_mm256_cmp_pd(near, C.ath, _CMP_LT_OQ)) != 0);
}

/* The AVX2 path for callers, the line's checks included (as fspi_clip_cb_avx512). */
__attribute__((target("avx2,fma"))) int fspi_clip_cb_avx2_small(fsp_clip_result *res,
                                                                 const fsp_clip_poly *P,
                                                                 const fsp_clip_line *L)
{
    int r;
#ifdef EXP_SPH1
    if (fspi_clip_outside_sphere(P, L))
        return fspi_clip_miss(res);
#endif
    r = cb256_small(res, P, L);
    return r >= 0 ? r : fspi_clip_exact_query(res, P, L);
}

static int have_avx2(void)
{
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}

/* The AVX-512 path for callers: the pass, then zmm16..31 cleared and vzeroupper. The pass
 * uses zmm16..31, which vzeroupper leaves dirty, and dirty upper state made the caller's
 * later non-VEX SSE code (measured: the textbook Cyrus-Beck, 2.7x slower at 256 facets)
 * merge into the full registers. */
__attribute__((target("avx512f"), noinline)) int fspi_clip_cb_avx512(fsp_clip_result *res,
                                                                      const fsp_clip_poly *P,
                                                                      const fsp_clip_line *L)
{
    int r = P->nf8 <= 16 ? cb512_small(res, P, L) : cb512_large(res, P, L);
    __asm__ volatile(FSPI_CLIP_ZMM_CLEAR_ASM ::: "memory");
    return r >= 0 ? r : fspi_clip_exact_query(res, P, L);
}

int fsp_clip_simd_avx2(void)
{
    return have_avx2();
}

int fsp_clip_simd_avx512(void)
{
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") != 0;
}

#else

int fsp_clip_simd_avx2(void)
{
    return 0;
}

int fsp_clip_simd_avx512(void)
{
    return 0;
}

#endif
