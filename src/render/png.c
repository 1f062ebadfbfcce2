/* src/render/png.c — PNG encoding to a sink and decoding from memory, with libpng. */
#include <setjmp.h>
#include <stdlib.h>
#include <string.h>

#include <png.h>

#include "facespline/render.h"
#include "render_int.h"

typedef struct png_io {
    fsp_sink_fn sink;
    void *user;
    int failed;
    fsp_diag *diag;
} png_io;

static void io_write(png_structp p, png_bytep data, png_size_t len)
{
    png_io *io = png_get_io_ptr(p);
    if (!io->failed && io->sink(io->user, (const char *)data, len) != 0)
        io->failed = 1;
}

static void io_flush(png_structp p)
{
    (void)p;
}

static void on_error(png_structp p, png_const_charp msg)
{
    png_io *io = png_get_error_ptr(p);
    fspi_render_diag(io->diag, "libpng", "%s", msg);
    png_longjmp(p, 1);
}

static void on_warning(png_structp p, png_const_charp msg)
{
    (void)p;
    (void)msg;
}

fsp_result fsp_png_encode(const fsp_image *img, const fsp_png_desc *desc, fsp_sink_fn sink,
                          void *user, fsp_diag *diag)
{
    png_structp p;
    png_infop info;
    png_io io;
    const int level = desc && desc->compression >= 0 ? (desc->compression > 9 ? 9 : desc->compression) : 1;
    const int bits = img->kind == FSP_PIXEL_U8 ? 8 : 16;
    int y;
    png_bytep *volatile rows = NULL;
    size_t stride;

    if (img->kind != FSP_PIXEL_U8 && img->kind != FSP_PIXEL_U16) {
        fspi_render_diag(diag, "png", "PNG holds 8- or 16-bit pixels only");
        return FSP_E_UNSUPPORTED;
    }
    stride = (size_t)img->width * 4 * (size_t)(bits / 8);
    io.sink = sink;
    io.user = user;
    io.failed = 0;
    io.diag = diag;
    p = png_create_write_struct(PNG_LIBPNG_VER_STRING, &io, on_error, on_warning);
    if (!p) {
        fspi_render_diag(diag, "libpng", "cannot create the writer");
        return FSP_E_UNSUPPORTED;
    }
    info = png_create_info_struct(p);
    if (!info) {
        png_destroy_write_struct(&p, NULL);
        fspi_render_diag(diag, "libpng", "cannot create the writer");
        return FSP_E_UNSUPPORTED;
    }
    if (setjmp(png_jmpbuf(p))) {
        png_destroy_write_struct(&p, &info);
        free(rows);
        return io.failed ? FSP_E_IO : FSP_E_UNSUPPORTED;
    }
    rows = malloc((size_t)img->height * sizeof *rows);
    if (!rows) {
        png_destroy_write_struct(&p, &info);
        fspi_render_diag(diag, "png", "out of memory");
        return FSP_E_NOMEM;
    }
    for (y = 0; y < img->height; y++)
        rows[y] = (png_bytep)img->rgba + (size_t)y * stride;
    png_set_write_fn(p, &io, io_write, io_flush);
    png_set_IHDR(p, info, (png_uint_32)img->width, (png_uint_32)img->height, bits,
                 PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_set_compression_level(p, level);
    png_set_filter(p, PNG_FILTER_TYPE_BASE,
                   level == 0 ? PNG_FILTER_NONE : level <= 3 ? PNG_FILTER_SUB : PNG_ALL_FILTERS);
    png_write_info(p, info);
    if (bits == 16)
        png_set_swap(p); /* our samples are host order; PNG stores big-endian */
    png_write_image(p, rows);
    png_write_end(p, info);
    png_destroy_write_struct(&p, &info);
    free(rows);
    return io.failed ? FSP_E_IO : FSP_OK;
}

fsp_result fsp_png_decode(unsigned char **rgba, int *width, int *height, const void *buf,
                          size_t len, fsp_diag *diag)
{
    png_image im;
    unsigned char *out;
    memset(&im, 0, sizeof im);
    im.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_memory(&im, buf, len)) {
        fspi_render_diag(diag, "png", "%s", im.message);
        return FSP_E_SYNTAX;
    }
    if (im.width < 1 || im.height < 1 || im.width > FSP_RENDER_MAX_SIZE ||
        im.height > FSP_RENDER_MAX_SIZE) {
        fspi_render_diag(diag, "png", "%ux%u: larger than %d on a side", (unsigned)im.width,
                    (unsigned)im.height, FSP_RENDER_MAX_SIZE);
        png_image_free(&im);
        return FSP_E_TOO_LARGE;
    }
    im.format = PNG_FORMAT_RGBA;
    out = malloc(PNG_IMAGE_SIZE(im));
    if (!out) {
        png_image_free(&im);
        fspi_render_diag(diag, "png", "out of memory");
        return FSP_E_NOMEM;
    }
    if (!png_image_finish_read(&im, NULL, out, 0, NULL)) {
        fspi_render_diag(diag, "png", "%s", im.message);
        free(out);
        png_image_free(&im);
        return FSP_E_SYNTAX;
    }
    *rgba = out;
    *width = (int)im.width;
    *height = (int)im.height;
    return FSP_OK;
}
