/* tests/fuzz/fuzz_mesh.c — the OBJ, PLY and VTK readers on arbitrary bytes: the count pass and
 * the store pass must agree, and the virtual scanner must take whatever they accept. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "facespline.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static fsp_scan scan;
static unsigned char scan_mem[16 * 16 * 37 + 15]; /* fsp_scan_bytes(16, 16) */

static void one(fsp_result (*read)(fsp_mesh *, const char *, size_t, fsp_diag *),
                const uint8_t *data, size_t size)
{
    fsp_mesh m;
    fsp_diag diag;
    fsp_cylinder_desc d;
    int nv, nt;
    memset(&m, 0, sizeof m);
    if (read(&m, (const char *)data, size, &diag) != FSP_OK)
        return;
    nv = m.nvertices;
    nt = m.ntriangles;
    m.max_vertices = nv;
    m.max_triangles = nt;
    m.max_vt = m.nvt;
    m.positions = malloc(sizeof *m.positions * (size_t)nv);
    m.texcoords = malloc(sizeof *m.texcoords * (size_t)nv);
    m.colors = malloc(sizeof *m.colors * (size_t)nv);
    m.triangles = malloc(sizeof *m.triangles * (size_t)(nt ? nt : 1));
    m.vt = malloc(sizeof *m.vt * (size_t)(m.nvt ? m.nvt : 1));
    m.max_faces = m.nfaces;
    m.max_indices = m.nindices;
    m.face_start = malloc(sizeof *m.face_start * (size_t)(m.nfaces + 1));
    m.face_vertices = malloc(sizeof *m.face_vertices * (size_t)(m.nindices ? m.nindices : 1));
    m.face_line = malloc(sizeof *m.face_line * (size_t)(m.nfaces ? m.nfaces : 1));
    if (read(&m, (const char *)data, size, &diag) != FSP_OK || m.nvertices != nv || m.ntriangles != nt ||
        m.face_start[m.nfaces] != m.nindices) {
        fprintf(stderr, "store pass disagrees: %d:%s: %s\n", diag.line, diag.field, diag.message);
        abort();
    }
    if (fsp_scan_init(&scan, 16, 16, scan_mem, sizeof scan_mem) != FSP_OK)
        abort();
    memset(&d, 0, sizeof d);
    d.rows = 16;
    d.cols = 16;
    (void)fsp_scan_from_mesh(&scan, NULL, &m, &d, &diag);
    d.axis_auto = 1;
    (void)fsp_scan_from_mesh(&scan, NULL, &m, &d, &diag);
    free(m.positions);
    free(m.texcoords);
    free(m.colors);
    free(m.triangles);
    free(m.vt);
    free(m.face_start);
    free(m.face_vertices);
    free(m.face_line);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    one(fsp_mesh_read_obj, data, size);
    one(fsp_mesh_read_vtk, data, size);
    one(fsp_mesh_read_ply, data, size);
    return 0;
}
