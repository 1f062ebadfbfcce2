/* tools/features/image.c — images for the tools: PNG reading, sampling, the scan as a texture. */
#include <stdlib.h>
#include <string.h>

#include "facespline/render.h"
#include "image.h"
#include "tool.h"

int tool_image_read_png(tool_image *img, const char *path)
{
    fsp_diag diag = { 0, 0, -1, "", "" };
    size_t len;
    char *buf = tool_read_file_max(path, &len, TOOL_MAX_SMALL_FILE);
    fsp_result r;
    memset(img, 0, sizeof *img);
    if (!buf)
        return -1;
    r = fsp_png_decode(&img->rgba, &img->width, &img->height, buf, len, &diag);
    free(buf);
    if (r != FSP_OK) {
        tool_error("%s: cannot read as PNG: %s", path, diag.message[0] ? diag.message : fsp_result_string(r));
        img->rgba = NULL;
        return -1;
    }
    return 0;
}

unsigned char *tool_scan_texture(const fsp_scan *scan)
{
    size_t n = (size_t)scan->rows * (size_t)scan->cols, i;
    unsigned char *t = malloc(n * 4);
    if (!t)
        return NULL;
    for (i = 0; i < n; i++) {
        int k;
        for (k = 0; k < 3; k++) {
            float v = scan->has_color && scan->valid[i] ? scan->rgb[i][k] : 0.5f;
            v = v < 0 ? 0 : v > 1 ? 1 : v;
            t[4 * i + (size_t)k] = (unsigned char)(v * 255.0f + 0.5f);
        }
        t[4 * i + 3] = 255;
    }
    return t;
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
