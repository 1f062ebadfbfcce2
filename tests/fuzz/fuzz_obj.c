/* tests/fuzz/fuzz_obj.c — the OBJ reader and, on what it accepts, the polyhedron checks of
 * the clip module: any input gives a result code, never a crash or a read past the end. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "facespline.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fsp_obj_counts c, got;
    fsp_diag d;
    fsp_real *v;
    int *fs, *fv, *fl;
    const char *buf = (const char *)data;
    if (fsp_obj_count(&c, buf, size, &d) != FSP_OK)
        return 0;
    if (c.vertices > 100000 || c.indices > 400000)
        return 0;
    v = malloc(sizeof *v * 3 * (size_t)c.vertices);
    fs = malloc(sizeof *fs * ((size_t)c.faces + 1));
    fv = malloc(sizeof *fv * (size_t)c.indices);
    fl = malloc(sizeof *fl * (size_t)c.faces);
    if (v && fs && fv && fl && fsp_obj_read(v, fs, fv, fl, &got, &c, buf, size, &d) == FSP_OK) {
        fsp_polyhedron p;
        size_t ws = fsp_clip_workspace_size(got.vertices, got.faces, got.indices);
        void *work = ws ? malloc(ws) : NULL;
        fsp_clip_poly *clip;
        p.vertices = v;
        p.nvertices = got.vertices;
        p.facet_start = fs;
        p.facet_vertices = fv;
        p.nfacets = got.faces;
        p.planes = NULL;
        if (work && fsp_clip_build(&clip, &p, NULL, work, ws, &d) == FSP_OK) {
            fsp_clip_line L = { { 0.1, 0.2, 0.3 }, { 1, 0.5, 0.25 }, -1e300, 1e300 };
            fsp_clip_result r1, r2;
            fsp_clip_cyrus_beck(&r1, clip, &L);
            fsp_clip_walk(&r2, clip, &L);
            if (r1.hit != r2.hit)
                abort(); /* the methods must agree on anything the checks accept */
        }
        free(work);
    }
    free(v);
    free(fs);
    free(fv);
    free(fl);
    return 0;
}
