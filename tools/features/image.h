/* tools/features/image.h — reading images (PNG through libpng) for the tools. */
#ifndef FSP_TOOL_IMAGE_H
#define FSP_TOOL_IMAGE_H

#include "facespline.h"

/* An 8-bit RGBA image, rows top to bottom. */
typedef struct tool_image {
    int width, height;
    unsigned char *rgba;
} tool_image;

/* Reads a PNG of any bit depth and colour type as 8-bit RGBA (through the renderer's
 * decoder); 0 on success, else prints "NAME: PATH: reason" and returns -1. */
int tool_image_read_png(tool_image *img, const char *path);
void tool_image_free(tool_image *img);

/* Bilinear sample at texture coordinates (s, t) with t = 0 at the bottom row, as OBJ and
 * VTK define them; clamped at the edges. Writes r g b in 0..1. */
void tool_image_sample(const tool_image *img, double s, double t, float rgb[3]);

/* The scan's colours as a rows x cols RGBA8 texture in a malloc'ed buffer (NULL when
 * out of memory): grid row g is image row g (t = g / (R - 1)), column h is s = h / (C - 1),
 * as the fit maps them. Missing samples, and every sample of a scan without colour, are
 * grey. */
unsigned char *tool_scan_texture(const fsp_scan *scan);

#endif
