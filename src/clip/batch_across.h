/* src/clip/batch_across.h — Cyrus–Beck across lines, included by batch.c once per path with
 * BK_W (lanes: lines a vector, 4 for AVX2 or 8 for AVX-512) and BK_NAME (the function's
 * name) defined, under the path's target options. Each lane is one line; every plane is
 * broadcast to all lanes once per group.
 *
 * No division per plane: each lane keeps its best entry and exit as fractions a / b, and
 * a plane replaces the entry (b < 0) when a·be > ae·b, the exit (b > 0) when a·bx < ax·b
 * (both denominators of one sign, so the cross products compare the fractions); the
 * planes alternate between two such sets, merged at the end, so that no chain of
 * dependent operations runs through every plane. The sets start at 1 / -0 (-inf) and
 * 1 / +0 (+inf), which the first plane of each kind replaces. Two divisions a group give
 * the parameters.
 *
 * A lane is certified as the AVX-512 one-line path certifies (simd_x86.c): the interval
 * longer than the gap is a hit when its deciding parameters are finite and accurate,
 * shorter than minus the gap a miss. Beyond that the cross products need every plane's
 * |b| >= bth = BETA |s|_1 (so no b is zero and none near the line's direction: the
 * planes too close to call are among those) and products far from overflow and
 * underflow: |s|_1 > 1e-140 and (dmax + |p|_1) |s|_1 < 1e290; a product then errs by at
 * most 2u relative and 2^-1074 absolute, and the plane chosen meets the line within 3u |t|
 * plus 1e-300 of the best (the gap allows 4u T and more). A lane not so certified goes to
 * fsp_clip_cyrus_beck_simd() on its own (points, lines near parallel to a facet, lines
 * too close to call: that path hands those to the exact one). Writes res[0..n-1]
 * (n <= BK_W) and returns the hits. */

#if BK_W == 4
#define VD __m256d
#define VM __m256d /* a lane's mask is the sign bit (blendv's), or all ones */
#define V_SET1 _mm256_set1_pd
#define V_MUL _mm256_mul_pd
#define V_SUB _mm256_sub_pd
#define V_DIV _mm256_div_pd
#define V_MIN _mm256_min_pd
#define V_MAX _mm256_max_pd
#define V_FMA _mm256_fmadd_pd   /* a b + c */
#define V_FNMA _mm256_fnmadd_pd /* c - a b */
#define V_ABS(x) _mm256_and_pd(x, _mm256_castsi256_pd(_mm256_set1_epi64x(INT64_MAX)))
#define M_CMP(a, b, op) _mm256_cmp_pd(a, b, op)
#define M_SIGN(b) (b)                     /* the lanes with the sign bit of b set */
#define M_AND(m, k) _mm256_and_pd(m, k)
#define M_ANDNOT(k, m) _mm256_andnot_pd(k, m) /* m and not k */
#define M_OR(m, k) _mm256_or_pd(m, k)
#define M_BITS(m) (unsigned)_mm256_movemask_pd(m)
#define V_BLEND(m, old, new) _mm256_blendv_pd(old, new, m)
#else
#define VD __m512d
#define VM __mmask8
#define V_SET1 _mm512_set1_pd
#define V_MUL _mm512_mul_pd
#define V_SUB _mm512_sub_pd
#define V_DIV _mm512_div_pd
#define V_MIN _mm512_min_pd
#define V_MAX _mm512_max_pd
#define V_FMA _mm512_fmadd_pd
#define V_FNMA _mm512_fnmadd_pd
#define V_ABS(x) _mm512_abs_pd(x)
#define M_CMP(a, b, op) _mm512_cmp_pd_mask(a, b, op)
#define M_SIGN(b) _mm512_test_epi64_mask(_mm512_castpd_si512(b), _mm512_set1_epi64(INT64_MIN))
#define M_AND(m, k) ((VM)((m) & (k)))
#define M_ANDNOT(k, m) ((VM)((m) & ~(k)))
#define M_OR(m, k) ((VM)((m) | (k)))
#define M_BITS(m) (unsigned)(m)
#define V_BLEND(m, old, new) _mm512_mask_mov_pd(old, m, new)
#endif

/* A set of best entries (ae / be, plane je) and exits (ax / bx, plane jx), a lane each. */
typedef struct BK_CAT(BK_NAME, _set) {
    VD ae, be, je, ax, bx, jx;
} BK_CAT(BK_NAME, _set);
#define SET BK_CAT(BK_NAME, _set)

/* Plane (a, b, index j) into S where it is a better entry or exit. */
__attribute__((always_inline)) static inline void BK_CAT(BK_NAME, _plane)(SET *S, VD a, VD b,
                                                                          VD j)
{
    const VM neg = M_SIGN(b);
    const VM ge = M_AND(M_CMP(V_MUL(a, S->be), V_MUL(S->ae, b), _CMP_GT_OQ), neg);
    const VM lx = M_ANDNOT(neg, M_CMP(V_MUL(a, S->bx), V_MUL(S->ax, b), _CMP_LT_OQ));
    S->ae = V_BLEND(ge, S->ae, a);
    S->be = V_BLEND(ge, S->be, b);
    S->je = V_BLEND(ge, S->je, j);
    S->ax = V_BLEND(lx, S->ax, a);
    S->bx = V_BLEND(lx, S->bx, b);
    S->jx = V_BLEND(lx, S->jx, j);
}

/* Only the entry, and only the exit, of _plane(). */
__attribute__((always_inline)) static inline void BK_CAT(BK_NAME, _entry)(SET *S, VD a, VD b,
                                                                          VD j)
{
    const VM ge = M_AND(M_CMP(V_MUL(a, S->be), V_MUL(S->ae, b), _CMP_GT_OQ), M_SIGN(b));
    S->ae = V_BLEND(ge, S->ae, a);
    S->be = V_BLEND(ge, S->be, b);
    S->je = V_BLEND(ge, S->je, j);
}

__attribute__((always_inline)) static inline void BK_CAT(BK_NAME, _exit)(SET *S, VD a, VD b,
                                                                         VD j)
{
    const VM lx = M_ANDNOT(M_SIGN(b), M_CMP(V_MUL(a, S->bx), V_MUL(S->ax, b), _CMP_LT_OQ));
    S->ax = V_BLEND(lx, S->ax, a);
    S->bx = V_BLEND(lx, S->bx, b);
    S->jx = V_BLEND(lx, S->jx, j);
}

/* The lanes where parameter t of a plane with n · s = b is accurate: the one-line paths'
 * 2 (ea + |t| eb) <= c max(1, |t|) |b| (ea2 = 2 ea / c, eb2 = 2 eb / c). */
__attribute__((always_inline)) static inline VM BK_CAT(BK_NAME, _accurate)(VD t, VD b, VD ea2,
                                                                           VD eb2)
{
    const VD at = V_ABS(t);
    return M_CMP(V_FMA(at, eb2, ea2), V_MUL(V_MAX(at, V_SET1(1.0)), V_ABS(b)), _CMP_LE_OQ);
}

/* The lines L[ix[0..BK_W-1]] (the last one repeated past n) as p, s, t0, t1 a vector each. */
__attribute__((always_inline)) static inline void
BK_CAT(BK_NAME, _load)(VD v[8], const fsp_clip_line *L, const unsigned char *ix, int n)
{
#if BK_W == 4
    /* two 4 x 4 transposes: p0 p1 p2 s0 and s1 s2 t0 t1 of each line (the four lines'
     * addresses written out: as an array GCC keeps them on the stack) */
    const double *q0 = (const double *)(L + ix[0]);
    const double *q1 = (const double *)(L + ix[n > 1 ? 1 : 0]);
    const double *q2 = (const double *)(L + ix[n > 2 ? 2 : n - 1]);
    const double *q3 = (const double *)(L + ix[n > 3 ? 3 : n - 1]);
#define BK_T4(h)                                                                               \
    do {                                                                                       \
        const __m256d r0 = _mm256_loadu_pd(q0 + 4 * (h)), r1 = _mm256_loadu_pd(q1 + 4 * (h)); \
        const __m256d r2 = _mm256_loadu_pd(q2 + 4 * (h)), r3 = _mm256_loadu_pd(q3 + 4 * (h)); \
        const __m256d u0 = _mm256_unpacklo_pd(r0, r1), u1 = _mm256_unpackhi_pd(r0, r1);       \
        const __m256d u2 = _mm256_unpacklo_pd(r2, r3), u3 = _mm256_unpackhi_pd(r2, r3);       \
        v[4 * (h) + 0] = _mm256_permute2f128_pd(u0, u2, 0x20);                                 \
        v[4 * (h) + 1] = _mm256_permute2f128_pd(u1, u3, 0x20);                                 \
        v[4 * (h) + 2] = _mm256_permute2f128_pd(u0, u2, 0x31);                                 \
        v[4 * (h) + 3] = _mm256_permute2f128_pd(u1, u3, 0x31);                                 \
    } while (0)
    BK_T4(0);
    BK_T4(1);
#undef BK_T4
#else
    const double *q[BK_W];
    int l;
    for (l = 0; l < BK_W; l++)
        q[l] = (const double *)(L + ix[l < n ? l : n - 1]);
    {
        /* an 8 x 8 transpose: each line is one vector */
        __m512d r[8], u[8], w[8];
        for (l = 0; l < 8; l++)
            r[l] = _mm512_loadu_pd(q[l]);
        for (l = 0; l < 8; l += 2) {
            u[l] = _mm512_unpacklo_pd(r[l], r[l + 1]);     /* a0 b0 a2 b2 a4 b4 a6 b6 */
            u[l + 1] = _mm512_unpackhi_pd(r[l], r[l + 1]); /* a1 b1 a3 b3 ... */
        }
        for (l = 0; l < 2; l++) {
            /* 128-bit lanes: (0, 2 of u[l]) (0, 2 of u[l + 2]) and (1, 3) (1, 3) */
            w[l] = _mm512_shuffle_f64x2(u[l], u[l + 2], 0x88);
            w[l + 2] = _mm512_shuffle_f64x2(u[l], u[l + 2], 0xdd);
            w[l + 4] = _mm512_shuffle_f64x2(u[l + 4], u[l + 6], 0x88);
            w[l + 6] = _mm512_shuffle_f64x2(u[l + 4], u[l + 6], 0xdd);
        }
        for (l = 0; l < 2; l++) {
            v[l] = _mm512_shuffle_f64x2(w[l], w[l + 4], 0x88);
            v[l + 4] = _mm512_shuffle_f64x2(w[l], w[l + 4], 0xdd);
            v[l + 2] = _mm512_shuffle_f64x2(w[l + 2], w[l + 6], 0x88);
            v[l + 6] = _mm512_shuffle_f64x2(w[l + 2], w[l + 6], 0xdd);
        }
    }
#endif
}

/* Four answers (hit as 0 or 1, t_in, t_out, facet_in and facet_out as doubles) into
 * res[ix[0..m-1]], a 32-byte record each: int hit and its padding, t_in, t_out, the facets. */
typedef char BK_CAT(BK_NAME, _record_is_32)[sizeof(fsp_clip_result) == 32 &&
                                                    offsetof(fsp_clip_result, t_in) == 8 &&
                                                    offsetof(fsp_clip_result, facet_in) == 24
                                                ? 1
                                                : -1];

/* The records' two integer halves as 64-bit lanes (q0: hit and its padding; q3: facet_in
 * and facet_out) and the parameters, into res[ix[0..m-1]]. */
__attribute__((always_inline)) static inline void
BK_CAT(BK_NAME, _store_rows)(fsp_clip_result *res, const unsigned char *ix, int m, __m256d q0,
                             __m256d ti, __m256d to, __m256d q3)
{
    const __m256d u0 = _mm256_unpacklo_pd(q0, ti), u1 = _mm256_unpackhi_pd(q0, ti);
    const __m256d u2 = _mm256_unpacklo_pd(to, q3), u3 = _mm256_unpackhi_pd(to, q3);
    _mm256_storeu_pd((double *)(res + ix[0]), _mm256_permute2f128_pd(u0, u2, 0x20));
    if (m > 1)
        _mm256_storeu_pd((double *)(res + ix[1]), _mm256_permute2f128_pd(u1, u3, 0x20));
    if (m > 2)
        _mm256_storeu_pd((double *)(res + ix[2]), _mm256_permute2f128_pd(u0, u2, 0x31));
    if (m > 3)
        _mm256_storeu_pd((double *)(res + ix[3]), _mm256_permute2f128_pd(u1, u3, 0x31));
}

__attribute__((always_inline)) static inline void
BK_CAT(BK_NAME, _store)(fsp_clip_result *res, const unsigned char *ix, int m, __m256d h,
                        __m256d ti, __m256d to, __m256d fe, __m256d fx)
{
    const __m128i fe32 = _mm256_cvttpd_epi32(fe), fx32 = _mm256_cvttpd_epi32(fx);
    const __m256d q0 = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(_mm256_cvttpd_epi32(h)));
    const __m256d q3 = _mm256_castsi256_pd(_mm256_insertf128_si256(
        _mm256_castsi128_si256(_mm_unpacklo_epi32(fe32, fx32)), _mm_unpackhi_epi32(fe32, fx32),
        1));
    BK_CAT(BK_NAME, _store_rows)(res, ix, m, q0, ti, to, q3);
}

static int BK_NAME(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                   const unsigned char *ix, int n)
{
    const double c = 1.0 / (1e-12 - 2 * FSPI_CLIP_UNIT); /* as the AVX-512 path's */
    VD v[8], px, py, pz, sx, sy, sz, t0, t1, p1, s1, gaps, ea2, eb2, minb, te, tx, lo, hi, ds;
    VM in_e, in_x, ok, hit;
    SET A;
#if BK_W != 4
    SET B;
#endif
    int j, hits;
    unsigned redo;
    BK_CAT(BK_NAME, _load)(v, L, ix, n);
    px = v[0];
    py = v[1];
    pz = v[2];
    sx = v[3];
    sy = v[4];
    sz = v[5];
    t0 = v[6];
    t1 = v[7];
    /* check_line(): p and s finite, t0 <= t1 */
    assert(M_BITS(M_AND(M_AND(M_CMP(V_MAX(V_MAX(V_ABS(px), V_ABS(py)),
                                          V_MAX(V_ABS(pz), V_ABS(sx))),
                                    V_SET1(DBL_MAX), _CMP_LE_OQ),
                              M_CMP(V_MAX(V_ABS(sy), V_ABS(sz)), V_SET1(DBL_MAX), _CMP_LE_OQ)),
                        M_CMP(t0, t1, _CMP_LE_OQ))) == (1u << BK_W) - 1);
    A.ae = A.ax = V_SET1(1.0);
    A.be = V_SET1(-0.0);
    A.bx = V_SET1(0.0);
    A.je = A.jx = V_SET1(-1.0);
#if BK_W != 4
    B = A;
#endif
    /* A plane's a = d - n.p and b = n.s for the group's lines. */
#define BK_PLANE_A(j) \
    V_FNMA(V_SET1(P->nz[j]), pz, \
           V_FNMA(V_SET1(P->ny[j]), py, V_FNMA(V_SET1(P->nx[j]), px, V_SET1(P->nd[j]))))
#define BK_PLANE_B(j) \
    V_FMA(V_SET1(P->nz[j]), sz, V_FMA(V_SET1(P->ny[j]), sy, V_MUL(V_SET1(P->nx[j]), sx)))
    minb = V_SET1(INFINITY);
#if BK_W == 4
    /* AVX2 has 16 vector registers, too few for two sets: planes j and j + 1 are compared
     * first (their cross products serve both kinds: with b of one sign, a1 b0 > a0 b1 is
     * t1 > t0), and the better entry and exit of the two go into the one set. */
    for (j = 0; j + 1 < P->nf; j += 2) {
        const VD a0 = BK_PLANE_A(j);
        const VD b0 = BK_PLANE_B(j);
        const VD a1 = BK_PLANE_A(j + 1);
        const VD b1 = BK_PLANE_B(j + 1);
        const VD p = V_MUL(a1, b0), q = V_MUL(a0, b1);
        /* the entry is plane j + 1 where b1 < 0 and (b0 >= 0 or t1 > t0); the exit is
         * plane j + 1 where b1 >= 0 and (b0 < 0 or t1 < t0) (sign bits as masks) */
        const VM me = M_ANDNOT(M_ANDNOT(M_CMP(p, q, _CMP_GT_OQ), b0), b1);
        const VM mx = M_ANDNOT(b1, M_OR(M_CMP(p, q, _CMP_LT_OQ), b0));
        const VD j0 = V_SET1((double)j), j1 = V_SET1((double)(j + 1));
        minb = V_MIN(minb, V_MIN(V_ABS(b0), V_ABS(b1)));
        BK_CAT(BK_NAME, _entry)(&A, V_BLEND(me, a0, a1), V_BLEND(me, b0, b1),
                                V_BLEND(me, j0, j1));
        BK_CAT(BK_NAME, _exit)(&A, V_BLEND(mx, a0, a1), V_BLEND(mx, b0, b1),
                               V_BLEND(mx, j0, j1));
    }
#else
    for (j = 0; j + 1 < P->nf; j += 2) {
        const VD a0 = BK_PLANE_A(j);
        const VD b0 = BK_PLANE_B(j);
        const VD a1 = BK_PLANE_A(j + 1);
        const VD b1 = BK_PLANE_B(j + 1);
        minb = V_MIN(minb, V_MIN(V_ABS(b0), V_ABS(b1)));
        BK_CAT(BK_NAME, _plane)(&A, a0, b0, V_SET1((double)j));
        BK_CAT(BK_NAME, _plane)(&B, a1, b1, V_SET1((double)(j + 1)));
    }
#endif
    if (j < P->nf) {
        const VD a0 = BK_PLANE_A(j);
        const VD b0 = BK_PLANE_B(j);
        minb = V_MIN(minb, V_ABS(b0));
        BK_CAT(BK_NAME, _plane)(&A, a0, b0, V_SET1((double)j));
    }
#if BK_W != 4
    /* B's entry and exit into A's, by the same comparisons. */
    {
        const VM ge = M_CMP(V_MUL(B.ae, A.be), V_MUL(A.ae, B.be), _CMP_GT_OQ);
        const VM lx = M_CMP(V_MUL(B.ax, A.bx), V_MUL(A.ax, B.bx), _CMP_LT_OQ);
        A.ae = V_BLEND(ge, A.ae, B.ae);
        A.be = V_BLEND(ge, A.be, B.be);
        A.je = V_BLEND(ge, A.je, B.je);
        A.ax = V_BLEND(lx, A.ax, B.ax);
        A.bx = V_BLEND(lx, A.bx, B.bx);
        A.jx = V_BLEND(lx, A.jx, B.jx);
    }
#endif
#undef BK_PLANE_A
#undef BK_PLANE_B
    te = V_DIV(A.ae, A.be);
    tx = V_DIV(A.ax, A.bx);
    p1 = V_ABS(px) + V_ABS(py) + V_ABS(pz);
    s1 = V_ABS(sx) + V_ABS(sy) + V_ABS(sz);
    gaps = V_FMA(V_SET1(P->gap1), p1, V_FMA(V_SET1(64 * DBL_MIN), s1, V_SET1(P->gap0)));
    ea2 = V_MUL(V_SET1(2 * c * 8 * FSPI_CLIP_UNIT), p1 + P->dmax);
    eb2 = V_MUL(V_SET1(2 * c * 8 * FSPI_CLIP_UNIT), s1);
    in_e = M_CMP(t0, te, _CMP_GE_OQ);
    in_x = M_CMP(tx, t1, _CMP_GE_OQ);
    lo = V_BLEND(in_e, te, t0);
    hi = V_BLEND(in_x, tx, t1);
    ds = V_MUL(V_SUB(hi, lo), s1);
    hit = M_CMP(ds, gaps, _CMP_GT_OQ);
    /* A sure hit: longer than the gap, finite ends, each deciding parameter accurate; a
     * sure miss: shorter than minus the gap. Then the conditions of the cross products. */
    ok = M_AND(M_AND(hit, M_AND(M_CMP(te, V_SET1(-INFINITY), _CMP_GT_OQ),
                                M_CMP(tx, V_SET1(INFINITY), _CMP_LT_OQ))),
               M_AND(M_OR(in_e, BK_CAT(BK_NAME, _accurate)(te, A.be, ea2, eb2)),
                     M_OR(in_x, BK_CAT(BK_NAME, _accurate)(tx, A.bx, ea2, eb2))));
    ok = M_OR(ok, M_CMP(V_SUB(V_SET1(0.0), ds), gaps, _CMP_GT_OQ));
    ok = M_AND(ok, M_AND(M_CMP(minb, V_MUL(V_SET1(FSPI_CLIP_BETA), s1), _CMP_GE_OQ),
                         M_AND(M_CMP(s1, V_SET1(1e-140), _CMP_GT_OQ),
                               M_CMP(V_MUL(p1 + P->dmax, s1), V_SET1(1e290), _CMP_LT_OQ))));
    /* The answers, without a branch on the hit: t and facets of a miss are 0 and -1. */
#if BK_W == 4
    BK_CAT(BK_NAME, _store)(res, ix, n, _mm256_and_pd(hit, V_SET1(1.0)), _mm256_and_pd(hit, lo),
                            _mm256_and_pd(hit, hi),
                            _mm256_blendv_pd(V_SET1(-1.0), A.je, _mm256_andnot_pd(in_e, hit)),
                            _mm256_blendv_pd(V_SET1(-1.0), A.jx, _mm256_andnot_pd(in_x, hit)));
#else
    {
        const __m512d h = _mm512_maskz_mov_pd(hit, V_SET1(1.0)), i0 = _mm512_maskz_mov_pd(hit, lo);
        const __m512d o0 = _mm512_maskz_mov_pd(hit, hi);
        const __m512d fe = _mm512_mask_mov_pd(V_SET1(-1.0), (VM)(hit & ~in_e), A.je);
        const __m512d fx = _mm512_mask_mov_pd(V_SET1(-1.0), (VM)(hit & ~in_x), A.jx);
        BK_CAT(BK_NAME, _store)(res, ix, n < 4 ? n : 4, _mm512_castpd512_pd256(h),
                                _mm512_castpd512_pd256(i0), _mm512_castpd512_pd256(o0),
                                _mm512_castpd512_pd256(fe), _mm512_castpd512_pd256(fx));
        if (n > 4)
            BK_CAT(BK_NAME, _store)(res, ix + 4, n - 4, _mm512_extractf64x4_pd(h, 1),
                                    _mm512_extractf64x4_pd(i0, 1), _mm512_extractf64x4_pd(o0, 1),
                                    _mm512_extractf64x4_pd(fe, 1), _mm512_extractf64x4_pd(fx, 1));
    }
#endif
    hits = __builtin_popcount(M_BITS(hit) & ((1u << n) - 1));
    redo = ~M_BITS(ok) & ((1u << n) - 1);
    return bk_redo(res, P, L, ix, redo, hits);
}

#undef SET
#undef VD
#undef VM
#undef V_SET1
#undef V_MUL
#undef V_SUB
#undef V_DIV
#undef V_MIN
#undef V_MAX
#undef V_FMA
#undef V_FNMA
#undef V_ABS
#undef M_CMP
#undef M_SIGN
#undef M_AND
#undef M_ANDNOT
#undef M_OR
#undef M_BITS
#undef V_BLEND
