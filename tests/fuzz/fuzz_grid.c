/* tests/fuzz/fuzz_grid.c — fsp_scan_read on arbitrary bytes; a grid it accepts must write
 * and read back to the identical grid. */
#include "fuzz_util.h"

static fsp_scan first, again; /* about 10 MB each: never on the stack */

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_out out = { NULL, 0, 0 };
    fsp_diag diag;
    char *copy;
    size_t n, i;
    if (fsp_scan_read(&first, (const char *)data, size, &diag) != FSP_OK)
        return 0;
    if (fsp_scan_write(&first, fuzz_sink, &out) != FSP_OK)
        abort();
    copy = fuzz_exact_copy(&out);
    if (fsp_scan_read(&again, copy, out.len, &diag) != FSP_OK)
        abort();
    if (again.rows != first.rows || again.cols != first.cols ||
        again.has_color != first.has_color || again.has_cylinder != first.has_cylinder ||
        memcmp(again.cylinder, first.cylinder, sizeof first.cylinder) != 0)
        abort();
    n = (size_t)first.rows * (size_t)first.cols;
    for (i = 0; i < n; i++) {
        if (again.valid[i] != first.valid[i] ||
            memcmp(again.xyz[i], first.xyz[i], sizeof first.xyz[i]) != 0 ||
            memcmp(again.rgb[i], first.rgb[i], sizeof first.rgb[i]) != 0)
            abort();
    }
    free(copy);
    free(out.data);
    return 0;
}
