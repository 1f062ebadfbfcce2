/* include/facespline/tess.h — tessellation of the mask into triangles: what an engine does
 * every frame, and the point-by-point reference it is tested against.
 *
 * The grid: nu x nw vertices at regular parameter values spanning the whole domain, vertex
 * (i, j) (row i along u, column j along w) at u = 10 i / (nu - 1), w = 13 j / (nw - 1),
 * stored at index v = i * nw + j. Two triangles per cell, counter-clockwise seen from the
 * front (+z side of the face frame for a fitted face). Where the surface collapses (a
 * zero cross product dS/du x dS/dw, or dS/du or dS/dw at most 1e-12 of the largest
 * control point coordinate long: a row or column collapsed to one point, wherever that
 * point lies) the normal is taken a step inside the domain, and (0, 0, 1) when that
 * collapses too.
 *
 * Per frame, use a plan: the basis values of the nu + nw parameter values computed once,
 * in caller memory, then fsp_tess_run for each posed mask (about 0.03 ms at the default
 * grid, a hundred times faster than fsp_mask_tessellate; see enginebench in docs/engine.md).
 * Nothing here allocates. */
#ifndef FACESPLINE_TESS_H
#define FACESPLINE_TESS_H

#include <stddef.h>
#include <stdint.h>

#include "facespline/config.h"
#include "facespline/diag.h"
#include "facespline/mask.h"

/* The default grid, used wherever a size of 0 is given: 61 x 79 vertices. */
#define FSP_TESS_DEFAULT_NU 61
#define FSP_TESS_DEFAULT_NW 79
/* Each side of the grid is 2..FSP_TESS_MAX vertices. */
#define FSP_TESS_MAX 1024
/* Floats per vertex of the interleaved buffer: x y z, nx ny nz, s t. */
#define FSP_TESS_VERTEX_FLOATS 8

/* Point-by-point tessellation (the reference), of the refined surface (fsp_mask_eval:
 * the base plus its overlays). Buffers are the caller's; any of normals,
 * texcoords, params may be NULL:
 *   positions nu*nw*3, normals nu*nw*3, texcoords nu*nw*2 (s t), params nu*nw*2 (u w),
 *   indices 2*(nu-1)*(nw-1)*3.
 * Cells whose centre lies inside a trim are left out when skip_trimmed is set (the
 * renderer instead discards fragments per pixel). Returns the number of triangles
 * written, or -1 when nu or nw is outside 2..FSP_TESS_MAX. */
typedef struct fsp_tess {
    int nu, nw;            /* 0: FSP_TESS_DEFAULT_NU, FSP_TESS_DEFAULT_NW */
    int skip_trimmed;
    float *positions, *normals, *texcoords, *params;
    uint32_t *indices;
} fsp_tess;

int fsp_mask_tessellate(const fsp_mask *mask, const fsp_tess *tess);
/* The vertex and index counts for nu x nw (after defaults). */
int fsp_tess_vertex_count(int nu, int nw);
int fsp_tess_index_count(int nu, int nw);

/* ---- the per-frame tessellator ---- */

/* A plan for one grid size. It holds no pointers: it may be copied bytewise. */
typedef struct fsp_tess_plan fsp_tess_plan;

/* Bytes of the plan for nu x nw (0: the defaults); 0 when a side is outside
 * 2..FSP_TESS_MAX. 31 KB for the default grid, 380 KB at most (about half of it for
 * the overlays of refined masks). */
size_t fsp_tess_plan_size(int nu, int nw);

/* Lays out a plan for nu x nw (0: the defaults) in `mem` (8-byte aligned, `size` bytes)
 * and points *plan at it. Returns FSP_OK, FSP_E_RANGE for a side outside 2..FSP_TESS_MAX,
 * or FSP_E_BUFFER when size is below fsp_tess_plan_size(nu, nw) or mem is not 8-byte
 * aligned; on failure *plan is left as it was. */
fsp_result fsp_tess_plan_init(fsp_tess_plan **plan, int nu, int nw, void *mem, size_t size);

/* The grid of a plan. */
void fsp_tess_plan_grid(const fsp_tess_plan *plan, int *nu, int *nw);

/* Where fsp_tess_run writes; each may be NULL (NULL everywhere writes nothing).
 * `vertices` is the interleaved buffer an engine uploads as it is:
 * nu*nw*FSP_TESS_VERTEX_FLOATS floats, x y z nx ny nz s t per vertex. The others are
 * fsp_mask_tessellate's layout: positions, normals nu*nw*3; texcoords, params nu*nw*2. */
typedef struct fsp_tess_buffers {
    float *vertices;
    float *positions, *normals, *texcoords, *params;
} fsp_tess_buffers;

/* Tessellates `mask` on the plan's grid: the same vertices, normals, texture coordinates
 * and parameters as fsp_mask_tessellate, computed separably in single precision: positions
 * agree to about 1e-7 of the coordinates, normals to about 1e-6 for a mask near the
 * origin (model space; normals lose precision as the distance from the origin grows past
 * the mask's size). Where dS/du and dS/dw are near zero or near parallel the normal is
 * computed in double as fsp_mask_tessellate does. A vertex depends on its 4 x 4 control
 * points only, bit for bit (on a refined mask, and on the overlay control points whose
 * support holds it). A refined mask's overlays (facespline/refine.h) are resolved in
 * their frames once per call, in float from the plan's base basis at the overlay
 * lattice's points (in double where float cannot give a frame's direction, as for the
 * normals), and summed on the uniform lattice of the finest level (a level-1 overlay
 * refined to level 2 by the two-scale relation), then added to the positions and
 * partials separably as the base is, only on the grid rows and blocks of vertices their
 * rectangles reach; the grid stays the plan's. Returns
 * FSP_OK, or FSP_E_NOT_FINITE (nothing written) when a control point or an overlay
 * offset is not finite. */
fsp_result fsp_tess_run(const fsp_tess_plan *plan, const fsp_mask *mask,
                        const fsp_tess_buffers *out);

/* The triangles of the nu x nw grid (0: the defaults), as fsp_mask_tessellate writes them
 * without skip_trimmed: fsp_tess_index_count(nu, nw) indices. An engine writes them once.
 * Returns the number of triangles, or -1 when a side is outside 2..FSP_TESS_MAX. */
int fsp_tess_indices(uint32_t *indices, int nu, int nw);

#endif
