/* tests/fuzz/fuzz_landmarks.c — fsp_landmarks_read on arbitrary bytes; landmarks it accepts
 * must write and read back identically. fsp_landmarks_check must not crash either. */
#include "fuzz_util.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fsp_landmarks first, again;
    fuzz_out out = { NULL, 0, 0 };
    fsp_diag diag;
    char *copy;
    if (fsp_landmarks_read(&first, (const char *)data, size, &diag) != FSP_OK)
        return 0;
    (void)fsp_landmarks_check(&first, 64, 64, &diag);
    if (fsp_landmarks_write(&first, fuzz_sink, &out) != FSP_OK)
        abort();
    copy = fuzz_exact_copy(&out);
    if (fsp_landmarks_read(&again, copy, out.len, &diag) != FSP_OK ||
        memcmp(first.row, again.row, sizeof first.row) != 0 ||
        memcmp(first.col, again.col, sizeof first.col) != 0)
        abort();
    free(copy);
    free(out.data);
    return 0;
}
