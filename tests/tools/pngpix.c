/* tests/tools/pngpix.c — prints what a PNG holds, for the CLI tests (the renderer's decoder).
 *   pngpix FILE                      "WIDTH HEIGHT"
 *   pngpix FILE X0 Y0 X1 Y1 M        "X Y R G B" (8-bit) for each pixel of [X0, X1) x [Y0, Y1)
 *                                    with no pure white (255 255 255) pixel within M of it,
 *                                    so that edges blended with a white background are left out
 * Exit 1 when the file cannot be read as PNG, 2 for bad arguments. */
#include <stdio.h>
#include <stdlib.h>

#include "facespline/render.h"

static int white(const unsigned char *p)
{
    return p[0] == 255 && p[1] == 255 && p[2] == 255;
}

int main(int argc, char **argv)
{
    FILE *f;
    unsigned char *buf = NULL, *rgba = NULL;
    size_t len = 0, cap = 0, got;
    int w, h, x0, y0, x1, y1, m, x, y, dx, dy;
    if (argc != 2 && argc != 7) {
        fprintf(stderr, "usage: pngpix FILE [X0 Y0 X1 Y1 M]\n");
        return 2;
    }
    if (!(f = fopen(argv[1], "rb"))) {
        perror(argv[1]);
        return 1;
    }
    do {
        if (len == cap) {
            unsigned char *nb = realloc(buf, cap = cap ? 2 * cap : 65536);
            if (!nb) {
                fclose(f);
                free(buf);
                return 1;
            }
            buf = nb;
        }
        got = fread(buf + len, 1, cap - len, f);
        len += got;
    } while (got > 0);
    fclose(f);
    if (fsp_png_decode(&rgba, &w, &h, buf, len, NULL) != FSP_OK) {
        fprintf(stderr, "pngpix: %s: not a readable PNG\n", argv[1]);
        free(buf);
        return 1;
    }
    free(buf);
    if (argc == 2) {
        printf("%d %d\n", w, h);
        free(rgba);
        return 0;
    }
    x0 = atoi(argv[2]), y0 = atoi(argv[3]), x1 = atoi(argv[4]), y1 = atoi(argv[5]), m = atoi(argv[6]);
    for (y = y0 < 0 ? 0 : y0; y < y1 && y < h; y++)
        for (x = x0 < 0 ? 0 : x0; x < x1 && x < w; x++) {
            int clear = 1;
            const unsigned char *p = rgba + 4 * ((size_t)y * (size_t)w + (size_t)x);
            for (dy = -m; dy <= m && clear; dy++)
                for (dx = -m; dx <= m && clear; dx++) {
                    int xx = x + dx, yy = y + dy;
                    if (xx < 0 || yy < 0 || xx >= w || yy >= h ||
                        white(rgba + 4 * ((size_t)yy * (size_t)w + (size_t)xx)))
                        clear = 0;
                }
            if (clear)
                printf("%d %d %d %d %d\n", x, y, p[0], p[1], p[2]);
        }
    free(rgba);
    return 0;
}
