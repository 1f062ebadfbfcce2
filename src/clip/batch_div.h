/* src/clip/batch_div.h — the AVX2 path's one-line small kernel (simd_x86.c, cb256_small)
 * across lines, a line a lane: included by batch.c under its AVX2 target options, after
 * batch_across.h's across_avx2 (whose line loads and answer stores it shares).
 *
 * Each lane computes what cb256_small() computes for its line: the same a, b and t = a / b
 * of each plane (cb256_block()'s operations in its order), the same entries (sign bit of b
 * set) and exits, the largest entry and smallest exit with the first plane at each, and
 * the same certificate (cbx_finish()'s: a sure miss, or a hit whose parameters are finite
 * and accurate where a plane decides them). So a lane it certifies gets the one-line
 * kernel's answer bit for bit, and one it does not goes to fsp_clip_cyrus_beck_simd() on
 * its own (which gives the one-line answer, or the exact path's). Where it differs, it is
 * stronger: a plane too close to call is any plane with |a| < ath, whatever its |b| (the
 * one-line kernel asks |b| < bth too); the line must have |s|_1 in (1e-290, 1e300) and
 * dmax + |p|_1 in (1e-280, 1e300), so that no a or b overflows (no t is NaN: a NaN needs
 * a = b = 0, and |a| < ath then) and b of a deciding plane is normal (the accuracy test
 * asks |b| >= eb2 or >= ea2 of it); and the plane's index rides in the six low bits of
 * its b (one blend for both), so the accuracy test takes |b| as that value times
 * (1 - 2^-45), below the true |b| of a normal b.
 *
 * A division a plane and line, against across_avx2()'s cross products: fewer operations
 * on the vector pipes that multiply and blend. (Eight lines a pass, two groups of four
 * sharing each plane's loads, measured no faster: the compiler spills the groups' state.)
 * Up to FSP_CLIP_BATCH_ACROSS planes (the index's six bits). */

/* blendv: new where the sign bit of m is set, else old. In assembly, since GCC rewrites
 * the intrinsic as a comparison of m with zero, one more instruction a blend. */
__attribute__((always_inline)) static inline __m256d blend256(__m256d old, __m256d new_,
                                                              __m256d m)
{
    __m256d r;
    __asm__("vblendvpd %3, %2, %1, %0" : "=x"(r) : "x"(old), "x"(new_), "x"(m));
    return r;
}

/* The planes' indices, each broadcast into the six low bits of b. */
static const long long div_index[FSP_CLIP_BATCH_ACROSS] = {
    0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21,
    22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43,
    44, 45, 46, 47, 48, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60, 61, 62, 63
};

/* Four lines as p, s, t0, t1 a vector each, and their best entries te (plane and b in be)
 * and exits tx (bx), and the least |a| of any plane. */
typedef struct div_group {
    __m256d px, py, pz, sx, sy, sz, t0, t1;
    __m256d te, tx, be, bx, mina;
} div_group;

__attribute__((always_inline)) static inline void div_load(div_group *G, const fsp_clip_line *L,
                                                           const unsigned char *ix, int n)
{
    __m256d v[8];
    across_avx2_load(v, L, ix, n);
    G->px = v[0];
    G->py = v[1];
    G->pz = v[2];
    G->sx = v[3];
    G->sy = v[4];
    G->sz = v[5];
    G->t0 = v[6];
    G->t1 = v[7];
    assert(_mm256_movemask_pd(_mm256_cmp_pd(G->t0, G->t1, _CMP_LE_OQ)) == 15);
    G->te = _mm256_set1_pd(-INFINITY);
    G->tx = _mm256_set1_pd(INFINITY);
    G->be = G->bx = _mm256_setzero_pd();
    G->mina = G->tx;
}

/* Plane (nx, ny, nz, nd) with index jv (as int64 lanes) into G. */
__attribute__((always_inline)) static inline void div_plane(div_group *G, __m256d nx, __m256d ny,
                                                            __m256d nz, __m256d nd, __m256d jv)
{
    const __m256d mag = _mm256_castsi256_pd(_mm256_set1_epi64x(INT64_MAX));
    const __m256d a =
        _mm256_fnmadd_pd(nz, G->pz, _mm256_fnmadd_pd(ny, G->py, _mm256_fnmadd_pd(nx, G->px, nd)));
    const __m256d b =
        _mm256_fmadd_pd(nz, G->sz, _mm256_fmadd_pd(ny, G->sy, _mm256_mul_pd(nx, G->sx)));
    const __m256d t = _mm256_div_pd(a, b);
    /* the entry where the sign bit of b is set (else -inf), the exit where it is clear
     * (else +inf), as cb256_block()'s blends make them */
    const __m256d e = blend256(_mm256_set1_pd(-INFINITY), t, b);
    const __m256d x = blend256(t, _mm256_set1_pd(INFINITY), b);
    const __m256d bj =
        _mm256_or_pd(_mm256_and_pd(b, _mm256_castsi256_pd(_mm256_set1_epi64x(~63LL))), jv);
    const __m256d ge = _mm256_cmp_pd(e, G->te, _CMP_GT_OQ);
    const __m256d lx = _mm256_cmp_pd(x, G->tx, _CMP_LT_OQ);
    G->mina = _mm256_min_pd(G->mina, _mm256_and_pd(a, mag));
    G->te = _mm256_max_pd(e, G->te);
    G->tx = _mm256_min_pd(x, G->tx);
    G->be = blend256(G->be, bj, ge);
    G->bx = blend256(G->bx, bj, lx);
}

/* The answers of G's lines into res[ix[0..n-1]] (n <= 4), certified lanes as cbx_finish()
 * certifies, the others from fsp_clip_cyrus_beck_simd(); returns the hits. */
__attribute__((always_inline)) static inline int
div_finish(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
           const unsigned char *ix, int n, const div_group *G)
{
    const double c = 1.0 / (1e-12 - 2 * FSPI_CLIP_UNIT); /* as cb256_setup()'s */
    const __m256d mag = _mm256_castsi256_pd(_mm256_set1_epi64x(INT64_MAX));
    const __m256d one = _mm256_set1_pd(1.0);
    /* |b| of the deciding plane is at least |bj| (1 - 2^-45): the index took 6 bits of 52.
     * So ea2 and eb2 are taken 1 + 2^-44 times larger, which covers 1 / (1 - 2^-45) and the
     * roundings this moves (a few units of 2^-53). */
    const double k = 2 * c * 8 * FSPI_CLIP_UNIT * (1 + 1.0 / 17592186044416.0);
    /* cb256_setup()'s constants of each line, in its order of operations */
    const __m256d p1 = _mm256_add_pd(
        _mm256_add_pd(_mm256_and_pd(G->px, mag), _mm256_and_pd(G->py, mag)),
        _mm256_and_pd(G->pz, mag));
    const __m256d s1 = _mm256_add_pd(
        _mm256_add_pd(_mm256_and_pd(G->sx, mag), _mm256_and_pd(G->sy, mag)),
        _mm256_and_pd(G->sz, mag));
    const __m256d ath =
        _mm256_add_pd(_mm256_set1_pd(P->ath0), _mm256_mul_pd(_mm256_set1_pd(P->ath1), p1));
    const __m256d dp = _mm256_add_pd(_mm256_set1_pd(P->dmax), p1);
    const __m256d ea2 = _mm256_mul_pd(_mm256_set1_pd(k), dp);
    const __m256d eb2 = _mm256_mul_pd(_mm256_set1_pd(k), s1);
    const __m256d gaps = _mm256_add_pd(
        _mm256_add_pd(_mm256_set1_pd(P->gap0), _mm256_mul_pd(_mm256_set1_pd(P->gap1), p1)),
        _mm256_mul_pd(_mm256_set1_pd(64 * DBL_MIN), s1));
    /* cbx_finish()'s tests, lane by lane */
    const __m256d lo = _mm256_max_pd(G->t0, G->te), hi = _mm256_min_pd(G->t1, G->tx);
    const __m256d ds = _mm256_mul_pd(_mm256_sub_pd(hi, lo), s1);
    const __m256d hit = _mm256_cmp_pd(ds, gaps, _CMP_GT_OQ);
    const __m256d miss =
        _mm256_cmp_pd(_mm256_xor_pd(ds, _mm256_set1_pd(-0.0)), gaps, _CMP_GT_OQ);
    const __m256d in_e = _mm256_cmp_pd(G->t0, G->te, _CMP_GE_OQ);
    const __m256d in_x = _mm256_cmp_pd(G->tx, G->t1, _CMP_GE_OQ);
    const __m256d ae = _mm256_and_pd(G->te, mag), ax = _mm256_and_pd(G->tx, mag);
    const __m256d acc_e = _mm256_cmp_pd(
        _mm256_fmadd_pd(ae, eb2, ea2),
        _mm256_mul_pd(_mm256_max_pd(ae, one), _mm256_and_pd(G->be, mag)),
        _CMP_LE_OQ);
    const __m256d acc_x = _mm256_cmp_pd(
        _mm256_fmadd_pd(ax, eb2, ea2),
        _mm256_mul_pd(_mm256_max_pd(ax, one), _mm256_and_pd(G->bx, mag)),
        _CMP_LE_OQ);
    const __m256d fin = _mm256_and_pd(_mm256_cmp_pd(G->te, _mm256_set1_pd(-INFINITY), _CMP_GT_OQ),
                                      _mm256_cmp_pd(G->tx, _mm256_set1_pd(INFINITY), _CMP_LT_OQ));
    /* |s|_1 and dmax + |p|_1 in (1e-280, 1e300), every |a| >= ath */
    const __m256d line = _mm256_and_pd(
        _mm256_and_pd(_mm256_cmp_pd(_mm256_min_pd(s1, dp), _mm256_set1_pd(1e-280), _CMP_GT_OQ),
                      _mm256_cmp_pd(_mm256_max_pd(s1, dp), _mm256_set1_pd(1e300), _CMP_LT_OQ)),
        _mm256_cmp_pd(G->mina, ath, _CMP_GE_OQ));
    const __m256d ok = _mm256_and_pd(
        _mm256_or_pd(_mm256_and_pd(_mm256_and_pd(hit, fin),
                                   _mm256_and_pd(_mm256_or_pd(in_e, acc_e),
                                                 _mm256_or_pd(in_x, acc_x))),
                     miss),
        line);
    const unsigned all = (1u << n) - 1;
    const unsigned redo = ~(unsigned)_mm256_movemask_pd(ok) & all;
    const int hits = __builtin_popcount((unsigned)_mm256_movemask_pd(hit) & all);
    /* The answers, without a branch on the hit: t and facets of a miss are 0 and -1. The
     * records' integers as 64-bit lanes: the hit as 0 or 1; a facet is its plane's index
     * (b's six low bits) or all ones (-1) where the lane misses or starts (ends) inside. */
    {
        const __m256i low6 = _mm256_set1_epi64x(63);
        const __m256d nhit = _mm256_cmp_pd(ds, gaps, _CMP_NGT_UQ);
        const __m256i fe = _mm256_or_si256(
            _mm256_and_si256(_mm256_castpd_si256(G->be), low6),
            _mm256_castpd_si256(_mm256_or_pd(in_e, nhit)));
        const __m256i fx = _mm256_or_si256(
            _mm256_and_si256(_mm256_castpd_si256(G->bx), low6),
            _mm256_castpd_si256(_mm256_or_pd(in_x, nhit)));
        across_avx2_store_rows(
            res, ix, n, _mm256_and_pd(hit, _mm256_castsi256_pd(_mm256_set1_epi64x(1))),
            _mm256_and_pd(hit, lo), _mm256_and_pd(hit, hi),
            _mm256_castsi256_pd(_mm256_blend_epi32(fe, _mm256_slli_epi64(fx, 32), 0xaa)));
    }
    return bk_redo(res, P, L, ix, redo, hits);
}

/* Plane j of P into G. */
__attribute__((always_inline)) static inline void div_plane_j(div_group *G, const fsp_clip_poly *P,
                                                              int j)
{
    div_plane(G, _mm256_broadcast_sd(P->nx + j), _mm256_broadcast_sd(P->ny + j),
              _mm256_broadcast_sd(P->nz + j), _mm256_broadcast_sd(P->nd + j),
              _mm256_castsi256_pd(_mm256_set1_epi64x(div_index[j])));
}

/* Lines L[ix[0..n-1]], n <= 4; the planes two a turn (half the loop's own instructions). */
__attribute__((always_inline)) static inline int div_avx2(fsp_clip_result *res,
                                                          const fsp_clip_poly *P,
                                                          const fsp_clip_line *L,
                                                          const unsigned char *ix, int n)
{
    div_group G;
    int j;
    div_load(&G, L, ix, n);
    for (j = 0; j + 1 < P->nf; j += 2) {
        div_plane_j(&G, P, j);
        div_plane_j(&G, P, j + 1);
    }
    if (j < P->nf)
        div_plane_j(&G, P, j);
    return div_finish(res, P, L, ix, n, &G);
}
