/* include/facespline/mesh.h — mesh files read from caller buffers.
 *
 * Wavefront OBJ, the subset a polyhedron or a scan mesh needs: `v x y z` (an optional
 * fourth w or three colour values are accepted and ignored) and `f` polygon faces whose
 * entries are `i`, `i/t`, `i//n` or `i/t/n` (1-based; negative counts back from the last
 * vertex read). `vt`, `vn`, `vp`, `o`, `g`, `s`, `usemtl`, `mtllib` and `l` lines are
 * skipped; any other keyword is a syntax error. OBJ has no magic line or version. Lines
 * end in LF or CRLF, `#` starts a comment, and the reader never reads past `len`. */
#ifndef FACESPLINE_MESH_H
#define FACESPLINE_MESH_H

#include <stddef.h>

#include "facespline/config.h"
#include "facespline/diag.h"

/* The most vertices, faces and face-vertex indices an OBJ may hold. */
#define FSP_OBJ_MAX_VERTICES (1 << 22)
#define FSP_OBJ_MAX_FACES (1 << 22)
#define FSP_OBJ_MAX_INDICES (1 << 24)

typedef struct fsp_obj_counts {
    int vertices;
    int faces;
    int indices; /* face-vertex entries over all faces */
} fsp_obj_counts;

/* Counts what fsp_obj_read will store, checking the whole file (the same checks and
 * results as fsp_obj_read). Returns FSP_OK; FSP_E_SYNTAX for a line that is not OBJ or
 * has trailing words; FSP_E_NOT_FINITE for a NaN or infinite coordinate; FSP_E_RANGE for
 * a face with fewer than 3 vertices or an index of no vertex; FSP_E_TOO_LARGE beyond the
 * FSP_OBJ_MAX_* limits; FSP_E_MISSING when there is no vertex or no face. diag has the
 * 1-based line. On failure *counts is unchanged. */
fsp_result fsp_obj_count(fsp_obj_counts *counts, const char *buf, size_t len, fsp_diag *diag);

/* Reads the OBJ into caller arrays sized by fsp_obj_count: vertices (3 per vertex),
 * face_start (faces + 1 offsets, face_start[0] = 0), face_vertices (0-based vertex
 * indices) and, when not NULL, face_line (the 1-based line of each face, for messages).
 * `cap` gives the array sizes; FSP_E_BUFFER when the file needs more. Other results as
 * fsp_obj_count. The file is checked in full before anything is stored, so on failure
 * the arrays and *got are left unchanged. */
fsp_result fsp_obj_read(fsp_real *vertices, int *face_start, int *face_vertices,
                        int *face_line, fsp_obj_counts *got, const fsp_obj_counts *cap,
                        const char *buf, size_t len, fsp_diag *diag);

#endif
