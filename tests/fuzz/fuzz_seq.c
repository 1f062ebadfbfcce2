/* tests/fuzz/fuzz_seq.c — the sequence reader on arbitrary input against the default AU
 * table: no crash, no read past the buffer; a sequence that reads samples everywhere. */
#include <stdint.h>
#include <stdlib.h>

#include "facespline.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static fsp_au_table t;
    static fsp_seq s;
    static int loaded;
    fsp_diag d;
    fsp_au_weights w;
    int f, n;
    if (!loaded) {
        if (fsp_au_table_default(&t) != FSP_OK)
            abort();
        loaded = 1;
    }
    if (fsp_seq_read(&s, (const char *)data, size, &t, &d) != FSP_OK)
        return 0;
    if (s.nkeys < 1 || s.fps < 1)
        abort();
    n = fsp_seq_frame_count(&s);
    for (f = -1; f <= n && f < 200; f++)
        fsp_seq_sample(&w, &s, f);
    return 0;
}
