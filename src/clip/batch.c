/* src/clip/batch.c — many lines a call (fsp_clip_batch), and one query by method. */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "clip_int.h"

#define BK_CAT_(a, b) a##b
#define BK_CAT(a, b) BK_CAT_(a, b)

/* Cyrus–Beck across lines on the AVX2 and AVX-512 paths (batch_across.h, intrinsics). The
 * portable path runs the one-line method: an earlier kernel across lines (a division per
 * plane) in vector extensions without AVX was slower than it (T 16: 95 ns a line with two
 * lanes, 400 with four, against 48 ns one line at a time). */
#if defined(__GNUC__) && !defined(FSP_NO_VECTOR_EXT) && FSPI_CLIP_X86
#define HAVE_ACROSS 1
#ifndef FSPI_BK_DIV_N
#define FSPI_BK_DIV_N 64 /* div_avx2() up to this many facets, across_avx2() above */
#endif
#include <immintrin.h>
/* The kernels below are compiled for their path's instructions: GCC's target pragmas, or
 * clang's equivalent (clang ignores the GCC ones, and the kernels would be plain SSE). */
#define FSPI_BK_PRAGMA_(x) _Pragma(#x)
#if defined(__clang__)
#define FSPI_BK_TARGET_PUSH(t) \
    FSPI_BK_PRAGMA_(clang attribute push(__attribute__((target(t))), apply_to = function))
#define FSPI_BK_TARGET_POP FSPI_BK_PRAGMA_(clang attribute pop)
#else
#define FSPI_BK_TARGET_PUSH(t) FSPI_BK_PRAGMA_(GCC push_options) FSPI_BK_PRAGMA_(GCC target(t))
#define FSPI_BK_TARGET_POP FSPI_BK_PRAGMA_(GCC pop_options)
#endif
FSPI_BK_TARGET_PUSH("avx2,fma")
#define BK_W 4
#define BK_NAME across_avx2
#include "batch_across.h"
#undef BK_W
#undef BK_NAME

/* blendv: new where the sign bit of m is set, else old. In assembly, since GCC rewrites
 * the intrinsic as a comparison of m with zero, one more instruction a blend. */
__attribute__((always_inline)) static inline __m256d blend256(__m256d old, __m256d new_,
                                                              __m256d m)
{
    __m256d r;
    __asm__("vblendvpd %3, %2, %1, %0" : "=x"(r) : "x"(old), "x"(new_), "x"(m));
    return r;
}

/* The planes' indices, one broadcast each into the low bits of a b (see div_avx2()). */
static const long long plane_index[FSP_CLIP_BATCH_ACROSS] = {
    0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21,
    22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43,
    44, 45, 46, 47, 48, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60, 61, 62, 63
};

/* The index in the six low bits of each lane, as a double. */
__attribute__((always_inline)) static inline __m256d index_of(__m256d bj)
{
    const __m256d two52 = _mm256_set1_pd(4503599627370496.0);
    return _mm256_sub_pd(_mm256_or_pd(_mm256_and_pd(bj, _mm256_castsi256_pd(_mm256_set1_epi64x(63))), two52), two52);
}

static int div_avx2(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L, int n)
{
    const double c = 1.0 / (1e-12 - 2 * FSPI_CLIP_UNIT); /* as cb256_setup()'s */
    const __m256d mag = _mm256_castsi256_pd(_mm256_set1_epi64x(INT64_MAX));
    const __m256d ninf = _mm256_set1_pd(-INFINITY), pinf = _mm256_set1_pd(INFINITY);
    const __m256d one = _mm256_set1_pd(1.0), sgn = _mm256_set1_pd(-0.0);
    const __m256d hi58 = _mm256_castsi256_pd(_mm256_set1_epi64x(~63LL));
    __m256d v[8], px, py, pz, sx, sy, sz, t0, t1, p1, s1, dp, ath, gaps, ea2, eb2, lo, hi, ds;
    __m256d te = ninf, tx = pinf, je, jx, be = _mm256_setzero_pd(), bx = be;
    __m256d mina = pinf, hit, miss, in_e, in_x, ok;
    int l, j, hits;
    unsigned redo;
    across_avx2_load(v, L, n);
    px = v[0];
    py = v[1];
    pz = v[2];
    sx = v[3];
    sy = v[4];
    sz = v[5];
    t0 = v[6];
    t1 = v[7];
    assert(_mm256_movemask_pd(_mm256_cmp_pd(t0, t1, _CMP_LE_OQ)) == 15);
    for (j = 0; j < P->nf; j++) {
        /* cb256_block()'s arithmetic */
        const __m256d nx = _mm256_broadcast_sd(P->nx + j), ny = _mm256_broadcast_sd(P->ny + j);
        const __m256d nz = _mm256_broadcast_sd(P->nz + j), nd = _mm256_broadcast_sd(P->nd + j);
        const __m256d a = _mm256_sub_pd(
            nd, _mm256_fmadd_pd(nz, pz, _mm256_fmadd_pd(ny, py, _mm256_mul_pd(nx, px))));
        const __m256d b = _mm256_fmadd_pd(nz, sz, _mm256_fmadd_pd(ny, sy, _mm256_mul_pd(nx, sx)));
        const __m256d t = _mm256_div_pd(a, b);
        /* +inf where the sign bit of b is set, else -inf: min(t, w) is the entry (or -inf),
         * max(t, w) the exit (or +inf), as cb256_block()'s blends */
        const __m256d w = _mm256_xor_pd(_mm256_and_pd(b, sgn), ninf);
        const __m256d e = _mm256_min_pd(t, w), x = _mm256_max_pd(t, w);
        /* b with the plane's index in its six low bits */
        const __m256d bj = _mm256_or_pd(_mm256_and_pd(b, hi58), _mm256_castsi256_pd(_mm256_set1_epi64x(plane_index[j])));
        const __m256d ge = _mm256_cmp_pd(e, te, _CMP_GT_OQ), lx = _mm256_cmp_pd(x, tx, _CMP_LT_OQ);
        mina = _mm256_min_pd(mina, _mm256_and_pd(a, mag));
        te = _mm256_max_pd(e, te);
        tx = _mm256_min_pd(x, tx);
        be = blend256(be, bj, ge);
        bx = blend256(bx, bj, lx);
    }
    je = index_of(be);
    jx = index_of(bx);
    /* cb256_setup()'s constants of each line, in its order of operations */
    p1 = _mm256_add_pd(_mm256_add_pd(_mm256_and_pd(px, mag), _mm256_and_pd(py, mag)),
                       _mm256_and_pd(pz, mag));
    s1 = _mm256_add_pd(_mm256_add_pd(_mm256_and_pd(sx, mag), _mm256_and_pd(sy, mag)),
                       _mm256_and_pd(sz, mag));
    ath = _mm256_add_pd(_mm256_set1_pd(P->ath0), _mm256_mul_pd(_mm256_set1_pd(P->ath1), p1));
    dp = _mm256_add_pd(_mm256_set1_pd(P->dmax), p1);
    ea2 = _mm256_mul_pd(_mm256_set1_pd(2 * c * 8 * FSPI_CLIP_UNIT), dp);
    eb2 = _mm256_mul_pd(_mm256_set1_pd(2 * c * 8 * FSPI_CLIP_UNIT), s1);
    gaps = _mm256_add_pd(
        _mm256_add_pd(_mm256_set1_pd(P->gap0), _mm256_mul_pd(_mm256_set1_pd(P->gap1), p1)),
        _mm256_mul_pd(_mm256_set1_pd(64 * DBL_MIN), s1));
    /* cbx_finish()'s tests, lane by lane */
    lo = _mm256_max_pd(t0, te);
    hi = _mm256_min_pd(t1, tx);
    ds = _mm256_mul_pd(_mm256_sub_pd(hi, lo), s1);
    hit = _mm256_cmp_pd(ds, gaps, _CMP_GT_OQ);
    miss = _mm256_cmp_pd(_mm256_xor_pd(ds, _mm256_set1_pd(-0.0)), gaps, _CMP_GT_OQ);
    in_e = _mm256_cmp_pd(t0, te, _CMP_GE_OQ);
    in_x = _mm256_cmp_pd(tx, t1, _CMP_GE_OQ);
    {
        /* |b| of the plane at least |bj| (1 - 2^-45) where b is normal: the index took
         * six bits of 52 */
        const __m256d low = _mm256_set1_pd(1 - 1.0 / 35184372088832.0);
        const __m256d ae = _mm256_and_pd(te, mag), ax = _mm256_and_pd(tx, mag);
        const __m256d acc_e = _mm256_cmp_pd(_mm256_fmadd_pd(ae, eb2, ea2),
                                            _mm256_mul_pd(_mm256_max_pd(ae, one),
                                                          _mm256_mul_pd(_mm256_and_pd(be, mag), low)),
                                            _CMP_LE_OQ);
        const __m256d acc_x = _mm256_cmp_pd(_mm256_fmadd_pd(ax, eb2, ea2),
                                            _mm256_mul_pd(_mm256_max_pd(ax, one),
                                                          _mm256_mul_pd(_mm256_and_pd(bx, mag), low)),
                                            _CMP_LE_OQ);
        const __m256d fin = _mm256_and_pd(_mm256_cmp_pd(te, ninf, _CMP_GT_OQ),
                                          _mm256_cmp_pd(tx, pinf, _CMP_LT_OQ));
        const __m256d line = _mm256_and_pd(
            _mm256_and_pd(_mm256_cmp_pd(s1, _mm256_set1_pd(1e-290), _CMP_GT_OQ),
                          _mm256_cmp_pd(s1, _mm256_set1_pd(1e300), _CMP_LT_OQ)),
            _mm256_and_pd(_mm256_and_pd(_mm256_cmp_pd(dp, _mm256_set1_pd(1e-280), _CMP_GT_OQ),
                                        _mm256_cmp_pd(dp, _mm256_set1_pd(1e300), _CMP_LT_OQ)),
                          _mm256_cmp_pd(mina, ath, _CMP_GE_OQ)));
        ok = _mm256_and_pd(_mm256_and_pd(hit, fin),
                           _mm256_and_pd(_mm256_or_pd(in_e, acc_e), _mm256_or_pd(in_x, acc_x)));
        ok = _mm256_and_pd(_mm256_or_pd(ok, miss), line);
    }
    /* The answers, without a branch on the hit: t and facets of a miss are 0 and -1. */
    across_avx2_store(res, n, _mm256_and_pd(hit, one), _mm256_and_pd(hit, lo),
                      _mm256_and_pd(hit, hi),
                      _mm256_blendv_pd(_mm256_set1_pd(-1.0), je, _mm256_andnot_pd(in_e, hit)),
                      _mm256_blendv_pd(_mm256_set1_pd(-1.0), jx, _mm256_andnot_pd(in_x, hit)));
    hits = __builtin_popcount((unsigned)_mm256_movemask_pd(hit) & ((1u << n) - 1));
    redo = ~(unsigned)_mm256_movemask_pd(ok) & ((1u << n) - 1);
    while (redo) {
        l = __builtin_ctz(redo);
        redo &= redo - 1;
        hits -= res[l].hit;
        hits += fsp_clip_cyrus_beck_simd(res + l, P, L + l);
    }
    return hits;
}

/* All groups of the batch on the AVX2 path. Compiled for AVX2 (not in the AVX-512
 * section below: a kernel inlined there could use AVX-512 instructions). */
__attribute__((noinline)) static size_t across_avx2_all(fsp_clip_result *res,
                                                        const fsp_clip_poly *P,
                                                        const fsp_clip_line *L, size_t n)
{
    size_t i, hits = 0;
    if (P->nf <= FSPI_BK_DIV_N) {
        for (i = 0; i < n; i += 4)
            hits += (size_t)div_avx2(res + i, P, L + i, n - i < 4 ? (int)(n - i) : 4);
        return hits;
    }
    for (i = 0; i < n; i += 4)
        hits += (size_t)across_avx2(res + i, P, L + i, n - i < 4 ? (int)(n - i) : 4);
    return hits;
}
FSPI_BK_TARGET_POP

FSPI_BK_TARGET_PUSH("avx512f")
#define BK_W 8
#define BK_NAME across_avx512
#include "batch_across.h"
#undef BK_W
#undef BK_NAME

/* All groups of the batch on the AVX-512 path, then zmm16..31 cleared and vzeroupper, as
 * the one-line path does (simd_x86.c: dirty upper state slows the caller's SSE code). */
__attribute__((noinline)) static size_t across_avx512_all(fsp_clip_result *res,
                                                          const fsp_clip_poly *P,
                                                          const fsp_clip_line *L, size_t n)
{
    size_t i, hits = 0;
    for (i = 0; i < n; i += 8)
        hits += (size_t)across_avx512(res + i, P, L + i, n - i < 8 ? (int)(n - i) : 8);
    __asm__ volatile(FSPI_CLIP_ZMM_CLEAR_ASM ::: "memory");
    return hits;
}

FSPI_BK_TARGET_POP
#else
#define HAVE_ACROSS 0
#endif

/* Cyrus–Beck across lines on the polyhedron's path. */
static size_t batch_across(fsp_clip_result *res, const fsp_clip_poly *P,
                           const fsp_clip_line *L, size_t n)
{
    size_t i, hits = 0;
#if HAVE_ACROSS
    if (P->avx512)
        return across_avx512_all(res, P, L, n);
    if (P->avx2)
        return across_avx2_all(res, P, L, n);
#endif
    for (i = 0; i < n; i++)
        hits += (size_t)fsp_clip_cyrus_beck_simd(res + i, P, L + i);
    return hits;
}

size_t fsp_clip_batch(fsp_clip_result *res, fsp_clip_method method, const fsp_clip_poly *poly,
                      const fsp_clip_line *lines, size_t n, void *scratch)
{
    size_t i, hits = 0;
    assert(res && poly && (lines || n == 0));
    if (method == FSP_CLIP_CYRUS_BECK_SIMD && poly->nf <= FSP_CLIP_BATCH_ACROSS)
        return batch_across(res, poly, lines, n);
    if (method == FSP_CLIP_WALK)
        return fspi_clip_walk_batch(res, poly, lines, n);
    for (i = 0; i < n; i++)
        hits += (size_t)fsp_clip_run(res + i, method, poly, lines + i, scratch);
    return hits;
}

int fsp_clip_run(fsp_clip_result *res, fsp_clip_method method, const fsp_clip_poly *poly,
                 const fsp_clip_line *line, void *scratch)
{
    switch (method) {
    case FSP_CLIP_CYRUS_BECK_SCALAR: return fsp_clip_cyrus_beck(res, poly, line);
    case FSP_CLIP_CYRUS_BECK_SIMD: return fsp_clip_cyrus_beck_simd(res, poly, line);
    case FSP_CLIP_DUAL_PLANE: return fsp_clip_dual_plane(res, poly, line, scratch);
    case FSP_CLIP_DUAL_PLANE_CUT: return fsp_clip_dual_plane_cut(res, poly, line, scratch);
    case FSP_CLIP_WALK: return fsp_clip_walk(res, poly, line);
    case FSP_CLIP_EXACT: return fsp_clip_exact(res, poly, line);
    default: assert(0 && "bad fsp_clip_method"); return 0;
    }
}

const char *fsp_clip_method_name(fsp_clip_method method)
{
    static const char *const names[FSP_CLIP_METHOD_COUNT] = {
        "cyrus_beck_scalar", "cyrus_beck_simd", "dual_plane", "dual_plane_cut", "walk", "exact"
    };
    if ((int)method < 0 || method >= FSP_CLIP_METHOD_COUNT)
        return NULL;
    return names[method];
}
