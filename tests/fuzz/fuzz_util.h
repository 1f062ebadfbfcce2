/* tests/fuzz/fuzz_util.h — what the fuzz targets share: a growing output sink and a
 * re-read from a buffer of exactly the written size (so an over-read is caught). */
#ifndef FSP_FUZZ_UTIL_H
#define FSP_FUZZ_UTIL_H

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "facespline.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

typedef struct fuzz_out {
    char *data;
    size_t len, cap;
} fuzz_out;

static int fuzz_sink(void *user, const char *data, size_t len)
{
    fuzz_out *o = user;
    if (o->len + len > o->cap) {
        size_t cap = o->cap ? o->cap : 4096;
        char *nd;
        while (o->len + len > cap)
            cap *= 2;
        nd = realloc(o->data, cap);
        if (!nd)
            abort();
        o->data = nd;
        o->cap = cap;
    }
    memcpy(o->data + o->len, data, len);
    o->len += len;
    return 0;
}

/* A malloc'd copy of the output of exactly its length (never NULL). */
static char *fuzz_exact_copy(const fuzz_out *o)
{
    char *c = malloc(o->len ? o->len : 1);
    if (!c)
        abort();
    if (o->len)
        memcpy(c, o->data, o->len);
    return c;
}

#endif
