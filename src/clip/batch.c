/* src/clip/batch.c — one query by method name, and many lines a call. */
#include "clip_int.h"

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
