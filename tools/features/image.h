/* tools/features/image.h — reading images (PNG through libpng, JPEG through libjpeg-turbo)
 * for the tools. */
#ifndef FSP_TOOL_IMAGE_H
#define FSP_TOOL_IMAGE_H

#include "facespline.h"

/* The longest side a texture is kept at in memory: a larger image is shrunk while it is
 * read, so a texture never takes more than 4096 x 4096 x 4 bytes (64 MiB) whatever its
 * file holds. The mask's grid is at most 512 x 512 samples and a texture is drawn on it,
 * so the detail lost is below what import samples and render draws. */
#define TOOL_IMAGE_MAX_SIDE 4096

/* An 8-bit RGBA image, rows top to bottom. */
typedef struct tool_image {
    int width, height;
    unsigned char *rgba;
    int file_width, file_height; /* the size in the file (larger when it was shrunk) */
} tool_image;

/* Reads a PNG (any bit depth and colour type) or a baseline or progressive JPEG as 8-bit
 * RGBA, telling them apart by their first bytes, not by the name. The file is at most
 * TOOL_MAX_SMALL_FILE bytes and at most FSP_RENDER_MAX_SIZE pixels on a side. An image
 * longer than TOOL_IMAGE_MAX_SIDE on a side is shrunk on read by the smallest integer
 * factor that brings it within (each output pixel the mean of a factor x factor block;
 * a JPEG first by its decoder's own 1/2, 1/4 or 1/8 scaling), so memory stays bounded:
 * the output, plus one row of the file for a PNG. An interlaced PNG that needs shrinking
 * is refused (it would have to be decoded whole).
 * 0 on success, else prints "NAME: PATH: cannot read as PNG|JPEG: reason" (or "not a PNG
 * or JPEG image") and returns -1. */
int tool_image_read(tool_image *img, const char *path);
void tool_image_free(tool_image *img);

/* Bilinear sample at texture coordinates (s, t) with t = 0 at the bottom row, as OBJ and
 * VTK define them; clamped at the edges. A coordinate that is NaN samples at 0 (the
 * left column, the bottom row), +inf and -inf at the edge they point to. Writes r g b in
 * 0..1. */
void tool_image_sample(const tool_image *img, double s, double t, float rgb[3]);

/* The scan's colours as a rows x cols RGBA8 texture in a malloc'ed buffer (NULL when
 * out of memory): grid row g is image row g (t = g / (R - 1)), column h is s = h / (C - 1),
 * as the fit maps them. Missing samples, and every sample of a scan without colour, are
 * grey. */
unsigned char *tool_scan_texture(const fsp_scan *scan);

#endif
