/* src/render/render_int.h — private pieces shared by the files of librender. */
#ifndef FSP_RENDER_INT_H
#define FSP_RENDER_INT_H

#include "facespline/render.h"

/* Column-major view and projection of `cam` for a width x height image (y flipped so the
 * first row read back is the top one), and the near and far distances used. */
void fspi_render_camera_matrices(const fsp_camera *cam, int width, int height, float view[16],
                            float proj[16], fsp_real *znear, fsp_real *zfar);

/* p through view and projection to normalised device coordinates. */
void fspi_render_project(const float view[16], const float proj[16], const fsp_real p[3],
                    fsp_real ndc[3]);

/* Fills diag (when not NULL) with a field and a formatted message. */
void fspi_render_diag(fsp_diag *diag, const char *field, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* The separable tessellator (tess.c): basis values cached per grid size. */
typedef struct fspi_render_tess {
    int nu, nw;
    fsp_real *bu, *bw;  /* per parameter value: order values, then order derivatives */
    int *su, *sw;       /* knot spans */
} fspi_render_tess;

/* Readies t for nu x nw (2..1024 each; checked by the caller). 0, or -1 out of memory. */
int fspi_render_tess_prepare(fspi_render_tess *t, int nu, int nw);
void fspi_render_tess_free(fspi_render_tess *t);
/* Fills positions, normals, texcoords and params of `out` (all required) exactly as
 * fsp_mask_tessellate lays them out. */
void fspi_render_tess_run(const fspi_render_tess *t, const fsp_mask *mask, const fsp_tess *out);
/* The triangles of fsp_mask_tessellate without skipping; returns their number. */
int fspi_render_tess_indices(uint32_t *idx, int nu, int nw);

#endif
