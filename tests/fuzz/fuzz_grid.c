/* tests/fuzz/fuzz_grid.c — fsp_scan_read on arbitrary bytes; a grid it accepts must write
 * and read back to the identical grid. Both scans get memory of exactly the size the
 * header asks for, so a read past it shows under AddressSanitizer. */
#include "fuzz_util.h"

static void *new_scan(fsp_scan *scan, int rows, int cols)
{
    size_t n = fsp_scan_bytes(rows, cols);
    void *mem = malloc(n);
    if (!mem || fsp_scan_init(scan, rows, cols, mem, n) != FSP_OK)
        abort();
    return mem;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_out out = { NULL, 0, 0 };
    fsp_scan first, again;
    fsp_diag diag;
    char *copy;
    void *mem_first, *mem_again;
    size_t n, i;
    int rows, cols;
    if (fsp_scan_read_size(&rows, &cols, (const char *)data, size, &diag) != FSP_OK)
        return 0;
    mem_first = new_scan(&first, rows, cols);
    if (fsp_scan_read(&first, (const char *)data, size, &diag) != FSP_OK) {
        free(mem_first);
        return 0;
    }
    if (first.rows != rows || first.cols != cols)
        abort();
    if (fsp_scan_write(&first, fuzz_sink, &out) != FSP_OK)
        abort();
    copy = fuzz_exact_copy(&out);
    mem_again = new_scan(&again, rows, cols);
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
    free(mem_first);
    free(mem_again);
    return 0;
}
