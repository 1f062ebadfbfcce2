/* src/clip/simd.c — fsp_clip_cyrus_beck_simd: the path fsp_clip_build chose for the
 * polyhedron (AVX-512, AVX2 or portable), after the checks the two narrower paths share. */
#include "clip_int.h"

fsp_clip_simd fsp_clip_simd_path(const fsp_clip_poly *poly)
{
    assert(poly);
    return poly->avx512 ? FSP_CLIP_SIMD_AVX512
           : poly->avx2 ? FSP_CLIP_SIMD_AVX2
                        : FSP_CLIP_SIMD_PORTABLE;
}

/* The paths that take the whole query below, apart: the caller's call to the two that do
 * not need them then costs no stack frame (measured 27 instructions a query before). */
__attribute__((noinline)) static int cb_bounded(fsp_clip_result *res, const fsp_clip_poly *P,
                                                const fsp_clip_line *L)
{
    fspi_clip_qbounds q;
    fspi_clip_check_line(L);
    if (fspi_clip_is_point(L))
        return fspi_clip_exact_query(res, P, L);
    if (fspi_clip_outside_sphere(P, L))
        return fspi_clip_miss(res);
    fspi_clip_make_bounds(&q, P, L);
#if FSPI_CLIP_X86
    if (P->avx2)
        return fspi_clip_cb_avx2(res, P, L, &q);
#endif
    return fspi_clip_cb_portable(res, P, L, &q);
}

int fsp_clip_cyrus_beck_simd(fsp_clip_result *res, const fsp_clip_poly *P,
                             const fsp_clip_line *L)
{
    assert(res && P);
#if FSPI_CLIP_X86
    if (P->avx512)
        return fspi_clip_cb_avx512(res, P, L); /* checks the line itself */
    if (P->avx2 && P->nf8 <= 16)
        return fspi_clip_cb_avx2_small(res, P, L); /* so does this */
#endif
    return cb_bounded(res, P, L);
}
