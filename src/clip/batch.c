/* src/clip/batch.c — many lines a call (fsp_clip_batch), and one query by method. */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "clip_int.h"

#define BK_CAT_(a, b) a##b
#define BK_CAT(a, b) BK_CAT_(a, b)

/* The lanes of a group in the bit set redo, which the group could not certify, each alone
 * through the one-line method: lane l is line L[ix[l]], its answer res[ix[l]]. The answers
 * replace the group's, and the hits count follows. Returns it. */
static inline int bk_redo(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                          const unsigned char *ix, unsigned redo, int hits)
{
    while (redo) {
        const int l = ix[__builtin_ctz(redo)];
        redo &= redo - 1;
        hits -= res[l].hit;
        hits += fsp_clip_cyrus_beck_simd(res + l, P, L + l);
    }
    return hits;
}

/* Cyrus–Beck across lines on the AVX2 and AVX-512 paths (batch_div.h and batch_across.h,
 * intrinsics). The portable path runs the one-line method: an earlier kernel across lines
 * (a division per plane) in vector extensions without AVX was slower than it (T 16: 95 ns
 * a line with two lanes, 400 with four, against 48 ns one line at a time). */
#if defined(__GNUC__) && !defined(FSP_NO_VECTOR_EXT) && FSPI_CLIP_X86
#define HAVE_ACROSS 1
/* The AVX2 path runs div_avx2() (batch_div.h) up to FSPI_BK_DIV_N facets and the
 * cross-product kernel across_avx2() (batch_across.h) above. With the default, every
 * facet count fsp_clip_batch runs across lines (FSP_CLIP_BATCH_ACROSS) takes div_avx2(),
 * which measured faster at each of 4 to 64 (T 16: 12.7 against 17.6 ns a line);
 * -DFSPI_BK_DIV_N=0 builds the cross products instead, to compare. At most 64: the
 * plane's index rides in six bits. */
#ifndef FSPI_BK_DIV_N
#define FSPI_BK_DIV_N FSP_CLIP_BATCH_ACROSS
#endif
typedef char fspi_bk_div_n_fits[FSPI_BK_DIV_N <= 64 && FSP_CLIP_BATCH_ACROSS <= 64 ? 1 : -1];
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

#include "batch_div.h"

/* The batches across lines take BK_CHUNK lines at a time. Each line that stays outside the
 * bounding sphere gets its miss at once, and the others, listed in ix, go through the
 * kernel four or eight at a time. No branch on a line: every answer is first written as a
 * miss, the sphere test runs on four lines a vector, and the lines inside are appended to
 * ix by a table of the 16 masks. The test is fspi_clip_outside_sphere()'s for a segment
 * (a whole line is the segment from -inf to +inf; a point's NaN fails it), so it certifies
 * what that certifies. Returns how many lines are listed (ix has 3 bytes to spare). */
#define BK_CHUNK 64
typedef char fspi_bk_chunk_fits[BK_CHUNK <= 252 && BK_CHUNK % 4 == 0 ? 1 : -1];

/* Every line of a chunk, in order (a chunk not culled). */
static const unsigned char bk_all[BK_CHUNK] = {
    0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21,
    22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43,
    44, 45, 46, 47, 48, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60, 61, 62, 63
};

/* Lines L[i..i+m-1] (m <= 4) of the chunk: their misses written, those inside the sphere
 * appended to ix at *k. */
__attribute__((always_inline)) static inline void bk_cull4(fsp_clip_result *res,
                                                           unsigned char *ix, int *k,
                                                           const fsp_clip_poly *P,
                                                           const fsp_clip_line *L, int i, int m)
{
    /* the lanes of each mask of lines inside, in order, a byte each */
    static const uint32_t lanes[16] = {
        0,          0,          1,          0x100,      2,          0x200,
        0x201,      0x20100,    3,          0x300,      0x301,      0x30100,
        0x302,      0x30200,    0x30201,    0x3020100
    };
    const __m256d miss = _mm256_castsi256_pd(_mm256_set_epi64x(-1, 0, 0, 0));
    const __m256d r2 = _mm256_set1_pd(P->radius * P->radius * (1 + 1e-6) * (1 + 1e-6));
    __m256d v[8], wx, wy, wz, ss, ws, tc, ex, ey, ez, d2, rhs;
    unsigned in;
    uint32_t add;
    int l;
    for (l = 0; l < m; l++)
        _mm256_storeu_pd((double *)(res + i + l), miss);
    across_avx2_load(v, L + i, bk_all, m);
    wx = _mm256_sub_pd(_mm256_set1_pd(P->c[0]), v[0]);
    wy = _mm256_sub_pd(_mm256_set1_pd(P->c[1]), v[1]);
    wz = _mm256_sub_pd(_mm256_set1_pd(P->c[2]), v[2]);
    ss = _mm256_fmadd_pd(v[5], v[5], _mm256_fmadd_pd(v[4], v[4], _mm256_mul_pd(v[3], v[3])));
    ws = _mm256_fmadd_pd(wz, v[5], _mm256_fmadd_pd(wy, v[4], _mm256_mul_pd(wx, v[3])));
    /* the clamp keeps a NaN (0 / 0, a point): max and min return their second operand when
     * one is NaN */
    tc = _mm256_min_pd(v[7], _mm256_max_pd(v[6], _mm256_div_pd(ws, ss)));
    ex = _mm256_fmsub_pd(tc, v[3], wx);
    ey = _mm256_fmsub_pd(tc, v[4], wy);
    ez = _mm256_fmsub_pd(tc, v[5], wz);
    d2 = _mm256_fmadd_pd(ez, ez, _mm256_fmadd_pd(ey, ey, _mm256_mul_pd(ex, ex)));
    rhs = _mm256_fmadd_pd(
        _mm256_set1_pd(16 * FSPI_CLIP_UNIT),
        _mm256_fmadd_pd(_mm256_mul_pd(tc, tc), ss,
                        _mm256_fmadd_pd(wz, wz, _mm256_fmadd_pd(wy, wy, _mm256_mul_pd(wx, wx)))),
        r2);
    in = (unsigned)_mm256_movemask_pd(_mm256_cmp_pd(d2, rhs, _CMP_NGT_UQ)) & ((1u << m) - 1);
    add = lanes[in] + (uint32_t)i * 0x01010101u;
    memcpy(ix + *k, &add, 4);
    *k += __builtin_popcount(in);
}

__attribute__((always_inline)) static inline int bk_cull(fsp_clip_result *res,
                                                         unsigned char *ix,
                                                         const fsp_clip_poly *P,
                                                         const fsp_clip_line *L, int n)
{
    int i, k = 0;
    for (i = 0; i + 4 <= n; i += 4)
        bk_cull4(res, ix, &k, P, L, i, 4);
    if (i < n)
        bk_cull4(res, ix, &k, P, L, i, n - i);
    return k;
}

/* The lines of the next chunk to give the kernel: all m of them in order (bk_all), or
 * those bk_cull() leaves (in buf), while culling pays. A culled line saves the kernel's
 * work on it, about 3 + 0.55 nf ns a line on the AVX2 path here, and the test costs every
 * line about 1.5 ns (AVX-512 2): so the cull pays where the share of lines it removes
 * exceeds about 3 / (nf + 5). It runs on a chunk while the last chunk it ran on removed
 * more than BK_CULL_A / (nf + BK_CULL_B) of its lines; after one that removed less, the
 * next BK_PROBE - 1 chunks go uncut, then one is tried again (lines that all hit pay the
 * test on one chunk in 16). -DBK_CULL_FORCE=0 or 1 never or always culls, to measure.
 * Returns the count. */
#ifndef BK_CULL_A
#define BK_CULL_A 3
#endif
#ifndef BK_CULL_B
#define BK_CULL_B 4
#endif
#define BK_PROBE 16
__attribute__((always_inline)) static inline int bk_list(fsp_clip_result *res,
                                                         unsigned char *buf,
                                                         const unsigned char **ix,
                                                         const fsp_clip_poly *P,
                                                         const fsp_clip_line *L, int m,
                                                         int *skip, fspi_clip_batch_stats *st)
{
    int k;
    if (st)
        st->chunks++;
#if defined(BK_CULL_FORCE)
    *skip = !BK_CULL_FORCE;
#endif
    if (*skip > 0) {
#if !defined(BK_CULL_FORCE)
        (*skip)--;
#endif
        *ix = bk_all;
        return m;
    }
    k = bk_cull(res, buf, P, L, m);
    *ix = buf;
    if (st) {
        st->culled_chunks++;
        st->culled_lines += (size_t)(m - k);
    }
#if !defined(BK_CULL_FORCE)
    if ((m - k) * (P->nf + BK_CULL_B) <= BK_CULL_A * m)
        *skip = BK_PROBE - 1;
#endif
    return k;
}

/* All groups of the batch on the AVX2 path. Compiled for AVX2 (not in the AVX-512
 * section below: a kernel inlined there could use AVX-512 instructions). */
__attribute__((noinline)) static size_t across_avx2_all(fsp_clip_result *res,
                                                        const fsp_clip_poly *P,
                                                        const fsp_clip_line *L, size_t n,
                                                        fspi_clip_batch_stats *st)
{
    size_t c, hits = 0;
    int skip = 0;
    for (c = 0; c < n; c += BK_CHUNK) {
        unsigned char buf[BK_CHUNK + 4];
        const unsigned char *ix;
        const int k = bk_list(res + c, buf, &ix, P, L + c,
                              n - c < BK_CHUNK ? (int)(n - c) : BK_CHUNK, &skip, st);
        int i;
        if (P->nf <= FSPI_BK_DIV_N) {
            /* full groups with n a constant, the loads and stores without their cases */
            for (i = 0; i + 4 <= k; i += 4)
                hits += (size_t)div_avx2(res + c, P, L + c, ix + i, 4);
            if (i < k)
                hits += (size_t)div_avx2(res + c, P, L + c, ix + i, k - i);
        } else {
            for (i = 0; i < k; i += 4)
                hits += (size_t)across_avx2(res + c, P, L + c, ix + i, k - i < 4 ? k - i : 4);
        }
    }
    return hits;
}
FSPI_BK_TARGET_POP

FSPI_BK_TARGET_PUSH("avx512f,avx2,fma")
#define BK_W 8
#define BK_NAME across_avx512
#include "batch_across.h"
#undef BK_W
#undef BK_NAME

/* All groups of the batch on the AVX-512 path, then zmm16..31 cleared and vzeroupper, as
 * the one-line path does (simd_x86.c: dirty upper state slows the caller's SSE code). */
__attribute__((noinline)) static size_t across_avx512_all(fsp_clip_result *res,
                                                          const fsp_clip_poly *P,
                                                          const fsp_clip_line *L, size_t n,
                                                          fspi_clip_batch_stats *st)
{
    size_t c, hits = 0;
    int skip = 0;
    for (c = 0; c < n; c += BK_CHUNK) {
        unsigned char buf[BK_CHUNK + 4];
        const unsigned char *ix;
        const int k = bk_list(res + c, buf, &ix, P, L + c,
                              n - c < BK_CHUNK ? (int)(n - c) : BK_CHUNK, &skip, st);
        int i;
        for (i = 0; i < k; i += 8)
            hits += (size_t)across_avx512(res + c, P, L + c, ix + i, k - i < 8 ? k - i : 8);
    }
    __asm__ volatile(FSPI_CLIP_ZMM_CLEAR_ASM ::: "memory");
    return hits;
}

FSPI_BK_TARGET_POP
#else
#define HAVE_ACROSS 0
#endif

/* Cyrus–Beck across lines on the polyhedron's path (clip_int.h). */
size_t fspi_clip_batch_across(fsp_clip_result *res, const fsp_clip_poly *P,
                              const fsp_clip_line *L, size_t n, fspi_clip_batch_stats *st)
{
    size_t i, hits = 0;
#if HAVE_ACROSS
    if (P->avx512)
        return across_avx512_all(res, P, L, n, st);
    if (P->avx2)
        return across_avx2_all(res, P, L, n, st);
#endif
    (void)st;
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
        return fspi_clip_batch_across(res, poly, lines, n, NULL);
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
