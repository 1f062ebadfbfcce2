/* tests/fuzz/fuzz_template.c — fsp_template_read on arbitrary bytes; a template it accepts
 * passes fsp_template_check and reads back from what fsp_template_write makes, node for node
 * (the writer keeps nine significant digits). */
#include <math.h>

#include "fuzz_util.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static fsp_template first, again;
    fuzz_out out = { NULL, 0, 0 };
    fsp_diag diag;
    char *copy;
    int i, j, k;
    if (fsp_template_read(&first, (const char *)data, size, &diag) != FSP_OK)
        return 0;
    if (fsp_template_check(&first, &diag) != FSP_OK)
        abort();
    if (fsp_template_write(&first, fuzz_sink, &out) != FSP_OK)
        abort();
    copy = fuzz_exact_copy(&out);
    if (fsp_template_read(&again, copy, out.len, &diag) != FSP_OK ||
        memcmp(first.valid, again.valid, sizeof first.valid) != 0)
        abort();
    for (i = 0; i < FSP_TEMPLATE_NU; i++)
        for (j = 0; j < FSP_TEMPLATE_NW; j++)
            for (k = 0; k < 3; k++)
                if (first.valid[i][j] && (!(fabs(first.nrm[i][j][k] - again.nrm[i][j][k]) <= 1e-8) ||
                                          !(fabs(first.pos[i][j][k] - again.pos[i][j][k]) <=
                                            1e-8 * fabs(first.pos[i][j][k]) + 1e-300)))
                    abort();
    free(copy);
    free(out.data);
    return 0;
}
