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

/* Triangles a draw call at most (fspi_render_set_batch): see draw_geometry. */
#define FSPI_RENDER_BATCH 8192

/* Draws r's triangles in calls of at most `triangles` each (0: FSPI_RENDER_BATCH); for the
 * tests, which compare batches with one call (INT_MAX). */
void fspi_render_set_batch(fsp_renderer *r, int triangles);

/* Fills diag (when not NULL) with a field and a formatted message. */
void fspi_render_diag(fsp_diag *diag, const char *field, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

#endif
