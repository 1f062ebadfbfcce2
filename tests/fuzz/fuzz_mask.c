/* tests/fuzz/fuzz_mask.c — fsp_mask_read on arbitrary bytes; a mask it accepts must write
 * and read back to the identical mask, its overlays included. */
#include "fuzz_util.h"

static int same_mask(const fsp_mask *a, const fsp_mask *b)
{
    int k;
    if (memcmp(a->cp, b->cp, sizeof a->cp) != 0 || a->ntrims != b->ntrims ||
        strcmp(a->texture, b->texture) != 0 || a->noverlays != b->noverlays ||
        memcmp(a->overlays, b->overlays, sizeof a->overlays) != 0 ||
        memcmp(a->ocp, b->ocp, sizeof a->ocp[0] * (size_t)fsp_refine_cp_count(a)) != 0)
        return 0;
    for (k = 0; k < a->ntrims; k++) {
        const fsp_trim *s = &a->trims[k], *t = &b->trims[k];
        if (strcmp(s->name, t->name) != 0 || s->n != t->n ||
            memcmp(s->uw, t->uw, sizeof s->uw[0] * (size_t)s->n) != 0)
            return 0;
    }
    return 1;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static fsp_mask first, again;
    fuzz_out out = { NULL, 0, 0 };
    fsp_diag diag;
    char *copy;
    if (fsp_mask_read(&first, (const char *)data, size, &diag) != FSP_OK)
        return 0;
    if (fsp_mask_write(&first, fuzz_sink, &out) != FSP_OK)
        abort();
    copy = fuzz_exact_copy(&out);
    if (fsp_mask_read(&again, copy, out.len, &diag) != FSP_OK || !same_mask(&first, &again))
        abort();
    free(copy);
    free(out.data);
    return 0;
}
