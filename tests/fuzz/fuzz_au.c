/* tests/fuzz/fuzz_au.c — the AU table reader on arbitrary input: no crash, no read past the
 * buffer, a refusal that names its line and field (once: the message does not start with
 * the field again, since the tools print both), and a table that reads back writes and
 * reads again to the same table. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "facespline.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

typedef struct { char buf[1 << 17]; size_t len; } out_buf;

static int sink(void *user, const char *d, size_t n)
{
    out_buf *o = user;
    if (o->len + n > sizeof o->buf)
        return 1;
    memcpy(o->buf + o->len, d, n);
    o->len += n;
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static fsp_au_table t, back;
    static out_buf o;
    fsp_diag d;
    fsp_au_weights w;
    memset(&d, 0, sizeof d);
    if (fsp_au_table_read(&t, (const char *)data, size, &d) != FSP_OK) {
        size_t n = strlen(d.field);
        if (n == 0 || d.line < 1 || (strncmp(d.message, d.field, n) == 0 && d.message[n] == ':'))
            abort();
        return 0;
    }
    o.len = 0;
    if (fsp_au_table_write(&t, sink, &o) != FSP_OK)
        abort();
    if (fsp_au_table_read(&back, o.buf, o.len, &d) != FSP_OK)
        abort();
    if (back.nau != t.nau || back.nexpr != t.nexpr)
        abort();
    fsp_au_weights_clear(&w);
    if (t.nexpr > 0 && fsp_au_weights_add_expr(&w, &t, t.expr[0].name, 1.0) != FSP_OK)
        abort();
    return 0;
}
