/* tools/features/export.h — a tessellated mask written as OBJ, PLY or glTF 2.0 (.gltf with
 * the buffer embedded as base64, or binary .glb) with one morph target per AU. */
#ifndef FSP_TOOL_EXPORT_H
#define FSP_TOOL_EXPORT_H

#include <stdint.h>
#include <stdio.h>

#include "facespline.h"

/* A tessellation of the (refined) surface in malloc'ed arrays: the nu x nw grid's vertices
 * (fsp_mask_tessellate), then, for a refined mask, those of the finer cells over its
 * overlays, then the vertices of the cuts along the trim curves. */
typedef struct tool_mesh {
    int nu, nw, nverts, ntris;
    float *positions, *normals, *texcoords; /* nverts * 3, * 3, * 2 */
    float *params;                         /* nverts * 2: (u, w) of each vertex */
    uint32_t *indices;                     /* ntris * 3 */
    int fallbacks;                         /* triangles cut the simple way (see below) */
} tool_mesh;

/* Tessellates `mask` on nu x nw (0: defaults) with the trim holes cut out along the trim
 * curves. A refined mask's grid is finer over its overlays: a cell whose centre lies in an
 * overlay's rectangle is split in four (half the spacing), a cell beside one is fanned from
 * its centre to the shared edges' midpoints, so the triangles still meet edge to edge.
 * Each triangle is cut to the part outside the trim polygons (Weiler-Atherton
 * on the triangle), so the hole's outline is the trim polygon itself, its vertices and the
 * points where its segments cross grid edges (each such point shared by the triangles on
 * both sides of the edge), at any resolution: a trim that crosses a triangle several times,
 * one whose tip pokes through an edge, one wholly inside a triangle (joined to it by a
 * bridge). A cut part is triangulated by ear clipping. A case the cut does not handle (two
 * crossings at one point of a triangle's boundary) is cut the simple way, at one crossing
 * per edge found by bisection, and counted in m->fallbacks. Returns 0, or -1 with a message. */
int tool_mesh_build(tool_mesh *m, const fsp_mask *mask, int nu, int nw);
/* The same with the holes (trims 1) or without them (trims 0: the whole surface). */
int tool_mesh_build_trims(tool_mesh *m, const fsp_mask *mask, int nu, int nw, int trims);
void tool_mesh_free(tool_mesh *m);

/* One morph target per AU: the surface displacement of each vertex at intensity 1: the
 * base's is the surface of the control-point displacements (the base is linear in them);
 * a refined mask's overlays add their own move, the offsets carried by the posed frames. */
typedef struct tool_morphs {
    int n;
    char names[FSP_AU_MAX][FSP_NAME_MAX + 8];
    float *deltas[FSP_AU_MAX];             /* position deltas, nverts * 3 each */
    float *ndeltas[FSP_AU_MAX];            /* normal deltas (posed at 1 minus the mesh's) */
    float weights[FSP_AU_MAX];             /* the default weights written in the mesh */
} tool_morphs;

/* Fills one target per AU of `table` for `neutral` on m's grid (m must be the tessellation
 * of `neutral`: its normals are the base of the normal deltas); names are "AU" + id, or
 * with `arkit` the ARKit name where the AU has one (fsp_au_arkit_name). `weights` (may be
 * NULL) gives the default weights. Returns 0, or -1 with a message. */
int tool_morphs_build(tool_morphs *t, const tool_mesh *m, const fsp_mask *neutral,
                      const fsp_au_table *table, const fsp_au_weights *weights, int arkit);
void tool_morphs_free(tool_morphs *t);

/* Checks that every position, normal, texture coordinate and (with t) morph delta and
 * weight is finite as a float: 0, or -1 with a message naming the first that is not. */
int tool_mesh_check_finite(const tool_mesh *m, const tool_morphs *t, const char *path);

/* Writers; each returns 0 or -1 (write error). `texture` is the image path as the output
 * should refer to it (NULL or "" for none). */
int tool_write_obj(FILE *f, const tool_mesh *m, const char *mtllib);
int tool_write_mtl(FILE *f, const char *texture);
int tool_write_ply(FILE *f, const tool_mesh *m, const char *texture);

/* glTF 2.0. `binary`: GLB, with the texture's bytes (image, image_len; PNG or JPEG, may be
 * NULL) embedded; otherwise JSON with a base64 data URI buffer and the texture by URI. */
typedef struct tool_gltf_desc {
    int binary;
    const char *texture_uri;               /* .gltf: the image's URI relative to the output */
    const unsigned char *image;            /* .glb: the image's bytes */
    size_t image_len;
    const char *image_mime;                /* "image/png" or "image/jpeg" */
    const tool_morphs *morphs;             /* NULL: no morph targets */
} tool_gltf_desc;
int tool_write_gltf(FILE *f, const tool_mesh *m, const tool_gltf_desc *desc);

/* "image/png", "image/jpeg" from the bytes' signature, or NULL. */
const char *tool_image_mime(const unsigned char *data, size_t len);

#endif
