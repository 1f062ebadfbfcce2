/* tests/fuzz/fuzz_mtl.c — the OBJ material statements and the MTL reader on arbitrary
 * bytes: every name they give lies inside the input, a material's map comes after its
 * `newmtl`, and the most used material is one of those counted. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "facespline.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void inside(const fsp_text_span *s, size_t size)
{
    if (s->len > size || s->off > size - s->len || s->line < 1)
        abort();
}

static void check_mtl(const fsp_mtl_texture *t, size_t size)
{
    if (t->map.len) {
        inside(&t->map, size);
        if (t->material_line < 1 || t->map.line <= t->material_line)
            abort();
    }
    if ((t->unknown > 0) != (t->unknown_line > 0))
        abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *buf = (const char *)data;
    fsp_obj_materials om;
    fsp_mtl_texture t;
    fsp_diag diag;
    int k;
    if (fsp_obj_read_materials(&om, buf, size, &diag) == FSP_OK) {
        for (k = 0; k < om.nlibs && k < FSP_OBJ_MAX_LIBS; k++)
            inside(&om.lib[k], size);
        for (k = 0; k < om.nmaterials && k < FSP_OBJ_MAX_MATERIALS; k++)
            inside(&om.material[k], size);
        if (om.most >= om.nmaterials || om.most >= FSP_OBJ_MAX_MATERIALS ||
            (om.nmaterials > 0 && om.most < 0))
            abort();
    }
    if (fsp_mtl_find_texture(&t, buf, size, NULL, 0, &diag) == FSP_OK)
        check_mtl(&t, size);
    if (fsp_mtl_find_texture(&t, buf, size, "skin", 4, &diag) == FSP_OK)
        check_mtl(&t, size);
    return 0;
}
