/* tools/common/image.c — PNG reading with libpng's simplified API. */
#include <png.h>
#include <stdlib.h>
#include <string.h>

#include "image.h"
#include "tool.h"

int tool_image_read_png(tool_image *img, const char *path)
{
    png_image png;
    memset(&png, 0, sizeof png);
    memset(img, 0, sizeof *img);
    png.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&png, path)) {
        tool_error("%s: cannot read as PNG: %s", path, png.message);
        return -1;
    }
    png.format = PNG_FORMAT_RGBA;
    if (png.width > 16384 || png.height > 16384) {
        tool_error("%s: %ux%u is larger than 16384x16384", path, png.width, png.height);
        png_image_free(&png);
        return -1;
    }
    img->rgba = malloc(PNG_IMAGE_SIZE(png));
    if (!img->rgba) {
        tool_error("%s: out of memory", path);
        png_image_free(&png);
        return -1;
    }
    if (!png_image_finish_read(&png, NULL, img->rgba, 0, NULL)) {
        tool_error("%s: %s", path, png.message);
        free(img->rgba);
        img->rgba = NULL;
        return -1;
    }
    img->width = (int)png.width;
    img->height = (int)png.height;
    return 0;
}

void tool_image_free(tool_image *img)
{
    free(img->rgba);
    img->rgba = NULL;
}

void tool_image_sample(const tool_image *img, double s, double t, float rgb[3])
{
    double x = s * (img->width - 1), y = (1.0 - t) * (img->height - 1), fx, fy;
    int x0, y0, x1, y1, c;
    if (x < 0)
        x = 0;
    if (y < 0)
        y = 0;
    if (x > img->width - 1)
        x = img->width - 1;
    if (y > img->height - 1)
        y = img->height - 1;
    x0 = (int)x;
    y0 = (int)y;
    x1 = x0 + 1 < img->width ? x0 + 1 : x0;
    y1 = y0 + 1 < img->height ? y0 + 1 : y0;
    fx = x - x0;
    fy = y - y0;
    for (c = 0; c < 3; c++) {
        const unsigned char *p = img->rgba;
        double a = p[(y0 * img->width + x0) * 4 + c], b = p[(y0 * img->width + x1) * 4 + c];
        double d = p[(y1 * img->width + x0) * 4 + c], e = p[(y1 * img->width + x1) * 4 + c];
        rgb[c] = (float)(((a * (1 - fx) + b * fx) * (1 - fy) + (d * (1 - fx) + e * fx) * fy) / 255.0);
    }
}
