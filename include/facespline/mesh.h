/* include/facespline/mesh.h — triangle meshes from OBJ, VTK legacy and PLY files, over
 * caller buffers (scanner.h turns a mesh into a range grid).
 *
 * Readers work in two calls: with mesh->positions NULL they only validate the input and
 * set nvertices and ntriangles (polygons are split into fans), so the caller can size
 * its buffers; with buffers they store the mesh. Either way a failing read leaves the
 * mesh untouched. The buffers' capacities are max_vertices and max_triangles. */
#ifndef FACESPLINE_MESH_H
#define FACESPLINE_MESH_H

#include <stddef.h>
#include <stdint.h>

#include "facespline/config.h"
#include "facespline/diag.h"

typedef struct fsp_mesh {
    int nvertices, ntriangles;
    int max_vertices, max_triangles;
    fsp_real (*positions)[3];  /* max_vertices; NULL: count only */
    fsp_real (*texcoords)[2];  /* max_vertices, or NULL to drop them */
    float (*colors)[3];        /* max_vertices, or NULL to drop them */
    uint32_t (*triangles)[3];  /* max_triangles, or NULL to keep only the polygons below */
    int has_texcoords;         /* the file gives a texture coordinate per vertex */
    int has_colors;            /* the file gives a colour (0..1) per vertex */
    /* OBJ only: the file's `vt` list, needed while reading to give vertices their
     * texture coordinates. The count pass sets nvt; NULL drops texture coordinates. */
    int nvt, max_vt;
    fsp_real (*vt)[2];
    /* Optional: the faces as the file gives them, before they are split into fans (OBJ,
     * PLY and VTK polygons). Face f has the 0-based vertex indices
     * face_vertices[face_start[f] .. face_start[f + 1] - 1] and comes from line
     * face_line[f] (0 where the file has no lines, as binary PLY). The count pass sets
     * nfaces and nindices; face_start holds max_faces + 1 values, face_vertices
     * max_indices, face_line max_faces (face_line may be NULL). */
    int nfaces, nindices, max_faces, max_indices;
    int *face_start, *face_vertices, *face_line;
} fsp_mesh;

/* The largest counts a reader accepts. */
#define FSP_MESH_MAX_VERTICES (1 << 24)
#define FSP_MESH_MAX_TRIANGLES (1 << 25)
#define FSP_MESH_MAX_INDICES (1 << 26)
/* Coordinates of this magnitude or more are refused: the head scanner squares them. */
#define FSP_MESH_MAX_COORD 1e150

/* Wavefront OBJ: `v X Y Z [R G B]`, `vt U V`, `f A B C ...` with `A`, `A/T`, `A//N` or
 * `A/T/N` corners (1-based, or negative: relative to the end). A vertex takes the texture
 * coordinate of the last face corner that names one for it. Other statements (vn, o, g,
 * s, usemtl, mtllib, l) are accepted and ignored here (fsp_obj_read_materials reads
 * usemtl and mtllib). A vertex coordinate of magnitude FSP_MESH_MAX_COORD or more is
 * FSP_E_RANGE at its line (field "v"). */
fsp_result fsp_mesh_read_obj(fsp_mesh *mesh, const char *buf, size_t len, fsp_diag *diag);

/* VTK legacy ASCII POLYDATA (versions 1.0 to 5.1): POINTS, POLYGONS (and VERTICES and
 * LINES, skipped), POINT_DATA with TEXTURE_COORDINATES (2 components) and COLOR_SCALARS
 * (3 or 4 components, the first three kept); other attributes of POINT_DATA and
 * CELL_DATA (SCALARS with LOOKUP_TABLE, NORMALS, VECTORS) are skipped. BINARY files,
 * other datasets, TRIANGLE_STRIPS and FIELD data are FSP_E_UNSUPPORTED. */
fsp_result fsp_mesh_read_vtk(fsp_mesh *mesh, const char *buf, size_t len, fsp_diag *diag);

/* Stanford PLY, `format ascii 1.0`, `binary_little_endian 1.0` or `binary_big_endian
 * 1.0`: the `vertex` element's x y z, colours red green blue (integer types scaled from
 * 0..255, float types in 0..1) and texture coordinates (s t, u v, texture_u texture_v or
 * texture_s texture_t), and the `face` element's vertex_indices (or vertex_index) list,
 * split into fans. Other properties and elements are read and skipped. */
fsp_result fsp_mesh_read_ply(fsp_mesh *mesh, const char *buf, size_t len, fsp_diag *diag);

/* ---- materials: what an OBJ's faces are painted with (Wavefront MTL) ----
 * The core only reads buffers: the caller opens the material libraries an OBJ names and
 * the image a material names. Names are spans of the caller's buffer (off, len), the rest
 * of their statement's line: leading and trailing blanks and a '#' comment dropped, and
 * one pair of enclosing double quotes removed, so a name may hold spaces. */
typedef struct fsp_text_span {
    size_t off, len;
    int line; /* the statement's line (1-based) */
} fsp_text_span;

#define FSP_OBJ_MAX_LIBS 8
#define FSP_OBJ_MAX_MATERIALS 64

typedef struct fsp_obj_materials {
    int nlibs;                                  /* `mtllib` statements, the first 8 kept */
    fsp_text_span lib[FSP_OBJ_MAX_LIBS];
    int nmaterials;                             /* distinct `usemtl` names, the first 64 kept */
    fsp_text_span material[FSP_OBJ_MAX_MATERIALS]; /* the first `usemtl` of each */
    long faces[FSP_OBJ_MAX_MATERIALS];          /* `f` statements while each was in use */
    int most;                                   /* the material with the most faces; -1: none */
} fsp_obj_materials;

/* The `mtllib` and `usemtl` statements of an OBJ (every other statement is left to
 * fsp_mesh_read_obj). FSP_E_SYNTAX (with the line) for an `mtllib` or `usemtl` without a
 * name; FSP_OK otherwise, `out` filled. */
fsp_result fsp_obj_read_materials(fsp_obj_materials *out, const char *buf, size_t len,
                                  fsp_diag *diag);

/* What an MTL file says of one material. */
typedef struct fsp_mtl_texture {
    int material_line;  /* its `newmtl` line; 0: the file has no such material */
    fsp_text_span map;  /* its `map_Kd` image (len 0: none), options such as -s, -o, -bm,
                         * -blendu, -clamp, -mm skipped */
    int unknown;        /* statements this reader does not know, skipped */
    int unknown_line;   /* the first of them (0: none) */
} fsp_mtl_texture;

/* Finds material `name` (name_len bytes; NULL: the first material with a `map_Kd`) in an
 * MTL buffer and its diffuse texture. Every statement of the file is checked: FSP_E_SYNTAX
 * (line, field) for a `newmtl` or `map_Kd` without a name, a map option without its
 * values or an unknown map option; unknown statements are counted, not refused. The first
 * `newmtl` of a name wins. FSP_OK otherwise, `out` filled (material_line 0 when the
 * material is not there). */
fsp_result fsp_mtl_find_texture(fsp_mtl_texture *out, const char *buf, size_t len,
                                const char *name, size_t name_len, fsp_diag *diag);

#endif
