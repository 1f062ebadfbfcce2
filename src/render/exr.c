/* src/render/exr.c — OpenEXR encoding with OpenEXRCore: half R G B A and a float Z,
 * scanlines, ZIP. OpenEXRCore writes with offsets (the chunk table comes last), so the file
 * is assembled in memory and handed to the sink in one piece. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* OpenEXRCore's headers use anonymous unions (C11); they are not ours to fix. */
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpedantic"
#endif
#include <openexr.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

#include "facespline/render.h"
#include "render_int.h"

typedef struct mem_file {
    unsigned char *data;
    size_t len, cap;
    int failed;
} mem_file;

static int64_t mem_write(exr_const_context_t ctxt, void *user, const void *buf, uint64_t sz,
                         uint64_t offset, exr_stream_error_func_ptr_t error_cb)
{
    mem_file *m = user;
    size_t end = (size_t)offset + (size_t)sz;
    (void)ctxt;
    (void)error_cb;
    if (end > m->cap) {
        size_t cap = m->cap ? m->cap : 1u << 16;
        unsigned char *nd;
        while (cap < end)
            cap *= 2;
        nd = realloc(m->data, cap);
        if (!nd) {
            m->failed = 1;
            return -1;
        }
        memset(nd + m->cap, 0, cap - m->cap);
        m->data = nd;
        m->cap = cap;
    }
    memcpy(m->data + offset, buf, (size_t)sz);
    if (end > m->len)
        m->len = end;
    return (int64_t)sz;
}

fsp_result fsp_exr_encode(const fsp_image *img, fsp_sink_fn sink, void *user, fsp_diag *diag)
{
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    exr_context_t ctx = NULL;
    exr_encode_pipeline_t enc;
    int part = 0, y, lines = 1, started = 0;
    size_t n = (size_t)img->width * (size_t)img->height;
    mem_file m;
    float *zinf = NULL;
    const float *rgba = img->rgba, *z = img->z;
    exr_result_t rv;
    fsp_result res = FSP_E_UNSUPPORTED;
    static const char *names[5] = { "R", "G", "B", "A", "Z" };
    int k;

    if (img->kind != FSP_PIXEL_F32) {
        fspi_render_diag(diag, "exr", "OpenEXR output needs float pixels");
        return FSP_E_UNSUPPORTED;
    }
    memset(&m, 0, sizeof m);
    memset(&enc, 0, sizeof enc);
    if (!z) {
        size_t i;
        zinf = malloc(n * sizeof *zinf);
        if (!zinf)
            return FSP_E_NOMEM;
        for (i = 0; i < n; i++)
            zinf[i] = (float)HUGE_VAL;
        z = zinf;
    }
    init.user_data = &m;
    init.write_fn = mem_write;
    init.flags = 0;
    rv = exr_start_write(&ctx, "image.exr", EXR_WRITE_FILE_DIRECTLY, &init);
    if (rv != EXR_ERR_SUCCESS)
        goto fail;
    rv = exr_add_part(ctx, "rgbaz", EXR_STORAGE_SCANLINE, &part);
    if (rv != EXR_ERR_SUCCESS)
        goto fail;
    rv = exr_initialize_required_attr_simple(ctx, part, img->width, img->height,
                                             EXR_COMPRESSION_ZIP);
    if (rv != EXR_ERR_SUCCESS)
        goto fail;
    for (k = 0; k < 5; k++) {
        rv = exr_add_channel(ctx, part, names[k], k < 4 ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT,
                             k < 3 ? EXR_PERCEPTUALLY_LOGARITHMIC : EXR_PERCEPTUALLY_LINEAR, 1, 1);
        if (rv != EXR_ERR_SUCCESS)
            goto fail;
    }
    rv = exr_write_header(ctx);
    if (rv != EXR_ERR_SUCCESS)
        goto fail;
    rv = exr_get_scanlines_per_chunk(ctx, part, &lines);
    if (rv != EXR_ERR_SUCCESS)
        goto fail;
    for (y = 0; y < img->height; y += lines) {
        exr_chunk_info_t ci;
        int c;
        rv = exr_write_scanline_chunk_info(ctx, part, y, &ci);
        if (rv != EXR_ERR_SUCCESS)
            goto fail;
        rv = started ? exr_encoding_update(ctx, part, &ci, &enc)
                     : exr_encoding_initialize(ctx, part, &ci, &enc);
        if (rv != EXR_ERR_SUCCESS)
            goto fail;
        for (c = 0; c < enc.channel_count; c++) {
            exr_coding_channel_info_t *ch = &enc.channels[c];
            const char *nm = ch->channel_name;
            size_t row0 = (size_t)y * (size_t)img->width;
            ch->user_data_type = EXR_PIXEL_FLOAT;
            ch->user_bytes_per_element = 4;
            if (!strcmp(nm, "Z")) {
                ch->user_pixel_stride = 4;
                ch->user_line_stride = 4 * img->width;
                ch->encode_from_ptr = (const uint8_t *)(z + row0);
            } else {
                int off = !strcmp(nm, "R") ? 0 : !strcmp(nm, "G") ? 1 : !strcmp(nm, "B") ? 2 : 3;
                ch->user_pixel_stride = 16;
                ch->user_line_stride = 16 * img->width;
                ch->encode_from_ptr = (const uint8_t *)(rgba + 4 * row0 + (size_t)off);
            }
        }
        if (!started) {
            rv = exr_encoding_choose_default_routines(ctx, part, &enc);
            if (rv != EXR_ERR_SUCCESS)
                goto fail;
            started = 1;
        }
        rv = exr_encoding_run(ctx, part, &enc);
        if (rv != EXR_ERR_SUCCESS)
            goto fail;
    }
    if (started)
        exr_encoding_destroy(ctx, &enc);
    started = 0;
    rv = exr_finish(&ctx);
    ctx = NULL;
    if (rv != EXR_ERR_SUCCESS || m.failed)
        goto fail;
    res = sink(user, (const char *)m.data, m.len) == 0 ? FSP_OK : FSP_E_IO;
    free(m.data);
    free(zinf);
    return res;
fail:
    fspi_render_diag(diag, "OpenEXR", "%s", m.failed ? "out of memory" : exr_get_default_error_message(rv));
    if (started)
        exr_encoding_destroy(ctx, &enc);
    if (ctx)
        exr_finish(&ctx);
    free(m.data);
    free(zinf);
    return m.failed ? FSP_E_NOMEM : FSP_E_UNSUPPORTED;
}
