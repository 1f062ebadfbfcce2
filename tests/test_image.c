/* tests/test_image.c — the tools' image reading and sampling (tools/features/image.c): PNG
 * and JPEG told apart by their bytes, JPEG against the same picture as PNG, large images
 * shrunk on read, sampling at non-finite texture coordinates. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <turbojpeg.h>
#include <zlib.h>

#include "facespline/render.h"
#include "image.h"
#include "import.h"
#include "testutil.h"

static char g_dir[64];

static int setup(void **state)
{
    (void)state;
    snprintf(g_dir, sizeof g_dir, "/tmp/fsp_image_XXXXXX");
    return mkdtemp(g_dir) ? 0 : -1;
}

static int teardown(void **state)
{
    char cmd[128];
    (void)state;
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_dir);
    return system(cmd) == 0 ? 0 : -1;
}

static void path_in(char *out, size_t cap, const char *name)
{
    snprintf(out, cap, "%s/%s", g_dir, name);
}

static void write_bytes(const char *path, const void *data, size_t len)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(data, 1, len, f), len);
    assert_int_equal(fclose(f), 0);
}

static int file_sink(void *user, const char *data, size_t len)
{
    return fwrite(data, 1, len, (FILE *)user) == len ? 0 : -1;
}

/* rgba (w x h) as a PNG through the renderer's encoder. */
static void write_png(const char *path, const unsigned char *rgba, int w, int h)
{
    fsp_image img;
    fsp_png_desc d;
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    memset(&d, 0, sizeof d);
    img.width = w;
    img.height = h;
    img.kind = FSP_PIXEL_U8;
    img.rgba = (void *)rgba;
    img.z = NULL;
    assert_int_equal(fsp_png_encode(&img, &d, file_sink, f, NULL), FSP_OK);
    assert_int_equal(fclose(f), 0);
}

/* rgba (w x h) as a JPEG of `quality` through libjpeg-turbo's encoder (4:4:4). */
static void write_jpeg(const char *path, const unsigned char *rgba, int w, int h, int quality)
{
    tjhandle tj = tjInitCompress();
    unsigned char *jpg = NULL;
    unsigned long len = 0;
    assert_non_null(tj);
    assert_int_equal(tjCompress2(tj, rgba, w, 0, h, TJPF_RGBA, &jpg, &len, TJSAMP_444, quality, 0), 0);
    write_bytes(path, jpg, len);
    tjFree(jpg);
    tjDestroy(tj);
}

/* A smooth picture (JPEG's kind): gradients and a slow wave, alpha opaque. */
static unsigned char *smooth_picture(int w, int h)
{
    unsigned char *p = malloc((size_t)w * (size_t)h * 4);
    int x, y;
    assert_non_null(p);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            unsigned char *q = p + ((size_t)y * (size_t)w + (size_t)x) * 4;
            q[0] = (unsigned char)(255 * x / (w - 1));
            q[1] = (unsigned char)(255 * y / (h - 1));
            q[2] = (unsigned char)(128 + 100 * sin(x * 0.07) * cos(y * 0.05));
            q[3] = 255;
        }
    return p;
}

/* The largest and the mean difference of the RGB channels of two w x h images. */
static void rgb_difference(const unsigned char *a, const unsigned char *b, int w, int h,
                           int *max, double *mean)
{
    size_t i, n = (size_t)w * (size_t)h;
    double sum = 0;
    *max = 0;
    for (i = 0; i < n; i++) {
        int c;
        for (c = 0; c < 3; c++) {
            int d = abs(a[4 * i + (size_t)c] - b[4 * i + (size_t)c]);
            sum += d;
            if (d > *max)
                *max = d;
        }
    }
    *mean = sum / (3.0 * (double)n);
}

static void png_reads_exactly_as_written(void **state)
{
    int w = 37, h = 23;
    unsigned char *pic = smooth_picture(w, h);
    char path[128];
    tool_image img;
    (void)state;
    path_in(path, sizeof path, "exact.png");
    write_png(path, pic, w, h);
    assert_int_equal(tool_image_read(&img, path), 0);
    assert_int_equal(img.width, w);
    assert_int_equal(img.height, h);
    assert_int_equal(img.file_width, w);
    assert_memory_equal(img.rgba, pic, (size_t)w * (size_t)h * 4);
    tool_image_free(&img);
    free(pic);
}

/* Quality 95 at 4:4:4 on a smooth picture: libjpeg's error is a few levels at most. */
static void jpeg_reads_as_the_same_picture_within_jpeg_tolerance(void **state)
{
    int w = 64, h = 48, max;
    double mean;
    unsigned char *pic = smooth_picture(w, h);
    char path[128];
    tool_image img;
    (void)state;
    path_in(path, sizeof path, "smooth.jpg");
    write_jpeg(path, pic, w, h, 95);
    assert_int_equal(tool_image_read(&img, path), 0);
    assert_int_equal(img.width, w);
    assert_int_equal(img.height, h);
    rgb_difference(img.rgba, pic, w, h, &max, &mean);
    assert_in_range(max, 0, 8);
    assert_near(mean, 0.0, 1.5);
    assert_int_equal(img.rgba[3], 255);
    tool_image_free(&img);
    free(pic);
}

/* The kind is the bytes', not the name's: a JPEG called .png reads, text called .jpg does
 * not, and a damaged JPEG is refused rather than half decoded. */
static void images_are_told_apart_by_their_bytes(void **state)
{
    int w = 16, h = 16;
    unsigned char *pic = smooth_picture(w, h);
    char path[128], bad[128], cut[128];
    tool_image img;
    size_t len;
    char *bytes;
    (void)state;
    path_in(path, sizeof path, "really_a_jpeg.png");
    write_jpeg(path, pic, w, h, 90);
    assert_int_equal(tool_image_read(&img, path), 0);
    assert_int_equal(img.width, w);
    tool_image_free(&img);
    path_in(bad, sizeof bad, "text.jpg");
    write_bytes(bad, "hello\n", 6);
    assert_int_equal(tool_image_read(&img, bad), -1);
    assert_null(img.rgba);
    bytes = test_read_file(path, &len);
    assert_non_null(bytes);
    path_in(cut, sizeof cut, "cut.jpg");
    write_bytes(cut, bytes, len / 2);
    assert_int_equal(tool_image_read(&img, cut), -1);
    free(bytes);
    free(pic);
}

/* A PNG wider than the kept side: each output pixel is the mean of a 2 x 2 block (one
 * row of blocks only half full at the bottom: a 1 x 2 or 2 x 1 mean). The picture's
 * blocks are a checker of 0 and 200 in red (mean 100), a value per block column in
 * green and per block row in blue, so the means are known exactly. */
static void large_png_is_shrunk_on_read_to_block_means(void **state)
{
    int w = TOOL_IMAGE_MAX_SIDE + 4, h = 7, x, y;
    unsigned char *pic = malloc((size_t)w * (size_t)h * 4);
    char path[128];
    tool_image img;
    (void)state;
    assert_non_null(pic);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            unsigned char *q = pic + ((size_t)y * (size_t)w + (size_t)x) * 4;
            q[0] = (unsigned char)((x + y) % 2 ? 200 : 0);
            q[1] = (unsigned char)((x / 2) % 251);
            q[2] = (unsigned char)(40 * (y / 2));
            q[3] = 255;
        }
    path_in(path, sizeof path, "wide.png");
    write_png(path, pic, w, h);
    assert_int_equal(tool_image_read(&img, path), 0);
    assert_int_equal(img.file_width, w);
    assert_int_equal(img.file_height, h);
    assert_int_equal(img.width, w / 2);
    assert_int_equal(img.height, (h + 1) / 2);
    for (y = 0; y < img.height; y++)
        for (x = 0; x < img.width; x++) {
            const unsigned char *q = img.rgba + ((size_t)y * (size_t)img.width + (size_t)x) * 4;
            /* the last row of blocks holds one row: red alternates 0/200 along it too */
            assert_int_equal(q[0], 100);
            assert_int_equal(q[1], x % 251);
            assert_int_equal(q[2], 40 * y);
            assert_int_equal(q[3], 255);
        }
    tool_image_free(&img);
    free(pic);
}

/* A JPEG twice the kept side: decoded at 1/2 by libjpeg-turbo's own scaling, the
 * picture's 2 x 2 block means within JPEG's tolerance. */
static void large_jpeg_is_scaled_on_read(void **state)
{
    int w = 40, h = 2 * TOOL_IMAGE_MAX_SIDE, max, x, y, k;
    unsigned char *pic = smooth_picture(w, h), *half = malloc((size_t)w * (size_t)h);
    char path[128];
    tool_image img;
    double mean;
    (void)state;
    assert_non_null(half);
    path_in(path, sizeof path, "tall.jpg");
    write_jpeg(path, pic, w, h, 95);
    assert_int_equal(tool_image_read(&img, path), 0);
    assert_int_equal(img.file_height, h);
    assert_int_equal(img.width, w / 2);
    assert_int_equal(img.height, h / 2);
    /* the picture's own 2 x 2 block means */
    for (y = 0; y < h / 2; y++)
        for (x = 0; x < w / 2; x++)
            for (k = 0; k < 4; k++) {
                int s = 0, i, j;
                for (i = 0; i < 2; i++)
                    for (j = 0; j < 2; j++)
                        s += pic[((size_t)(2 * y + i) * (size_t)w + (size_t)(2 * x + j)) * 4 + (size_t)k];
                half[((size_t)y * (size_t)(w / 2) + (size_t)x) * 4 + (size_t)k] = (unsigned char)((s + 2) / 4);
            }
    rgb_difference(img.rgba, half, w / 2, h / 2, &max, &mean);
    assert_in_range(max, 0, 10);
    assert_near(mean, 0.0, 2.0);
    tool_image_free(&img);
    free(half);
    free(pic);
}

/* Row 1 of the hostile table: texture coordinates of 1e308 interpolate to inf and, on a
 * one-pixel image, to NaN (inf * 0); every non-finite coordinate samples a pixel of the
 * image, never memory outside it. */
static void sampling_at_non_finite_coordinates_stays_in_the_image(void **state)
{
    unsigned char px[4] = { 10, 20, 30, 255 }, quad[16] = { 255, 0, 0, 255, 0, 255, 0, 255,
                                                             0, 0, 255, 255, 9, 9, 9, 255 };
    tool_image one = { 1, 1, px, 1, 1 }, two = { 2, 2, quad, 2, 2 };
    const double bad[] = { NAN, INFINITY, -INFINITY, 1.7976931348623157e308, -1e308 };
    float rgb[3];
    size_t i, j;
    (void)state;
    for (i = 0; i < sizeof bad / sizeof bad[0]; i++)
        for (j = 0; j < sizeof bad / sizeof bad[0]; j++) {
            tool_image_sample(&one, bad[i], bad[j], rgb);
            assert_near(rgb[0], 10 / 255.0, 1e-6);
            assert_near(rgb[2], 30 / 255.0, 1e-6);
        }
    /* NaN is 0: the left column, the bottom row (t = 0) */
    tool_image_sample(&two, NAN, NAN, rgb);
    assert_near(rgb[2], 1.0, 1e-6);
    tool_image_sample(&two, INFINITY, -INFINITY, rgb);
    assert_near(rgb[0], 9 / 255.0, 1e-6);
    tool_image_sample(&two, -INFINITY, INFINITY, rgb);
    assert_near(rgb[0], 1.0, 1e-6);
}

/* The real textured scan (Fran, a Cyberware head with its colour image) imports with its
 * texture as JPEG to the colours it gets from the PNG, within JPEG's tolerance. */
static void fran_imports_with_a_jpeg_texture_as_with_its_png(void **state)
{
    tool_image png;
    tool_import_opts o;
    fsp_scan *a, *b;
    char jpg[128];
    int i, k, n = 0;
    double sum = 0, max = 0;
    (void)state;
    if (tool_image_read(&png, "data/fran/fran_cut.png") != 0) {
        skip();
        return;
    }
    path_in(jpg, sizeof jpg, "fran_cut.jpg");
    write_jpeg(jpg, png.rgba, png.width, png.height, 95);
    memset(&o, 0, sizeof o);
    o.legacy = 1;
    o.rows = 49;
    o.cols = 45;
    o.texture = "data/fran/fran_cut.png";
    a = tool_import("data/fran/fran_cut.vtk", &o, NULL);
    o.texture = jpg;
    b = tool_import("data/fran/fran_cut.vtk", &o, NULL);
    assert_non_null(a);
    assert_non_null(b);
    assert_true(a->has_color && b->has_color);
    for (i = 0; i < a->rows * a->cols; i++) {
        assert_int_equal(a->valid[i], b->valid[i]);
        if (!a->valid[i])
            continue;
        for (k = 0; k < 3; k++) {
            double d = fabs(a->rgb[i][k] - b->rgb[i][k]);
            sum += d;
            n++;
            max = d > max ? d : max;
        }
    }
    assert_true(n > 3000);
    assert_near(sum / n, 0.0, 2.0 / 255);
    assert_near(max, 0.0, 16.0 / 255);
    free(a);
    free(b);
    tool_image_free(&png);
}

/* Fran again, as an OBJ whose MTL names her image as a JPEG (in a folder with a space,
 * behind map_Kd options): the import follows the material to the colours that
 * --texture of the same JPEG gives, and says where they came from. */
static void fran_obj_follows_its_material_to_a_jpeg(void **state)
{
    tool_image png;
    tool_import_opts o;
    tool_import_info info;
    fsp_mesh m;
    fsp_scan *a, *b;
    char path[160], obj[128], jpg[160];
    FILE *f;
    int i, k;
    (void)state;
    if (tool_image_read(&png, "data/fran/fran_cut.png") != 0 ||
        tool_load_mesh(&m, "data/fran/fran_cut.vtk") != 0) {
        skip();
        return;
    }
    snprintf(path, sizeof path, "%s/tex dir", g_dir);
    assert_int_equal(mkdir(path, 0700), 0);
    snprintf(jpg, sizeof jpg, "%s/tex dir/fran.jpg", g_dir);
    write_jpeg(jpg, png.rgba, png.width, png.height, 92);
    path_in(path, sizeof path, "fran.mtl");
    f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "# Fran\nnewmtl plain\nKd 1 0 0\nnewmtl skin\nKd 1 1 1\nmap_Kd -s 1 1 -bm 1 tex dir/fran.jpg\n");
    assert_int_equal(fclose(f), 0);
    path_in(obj, sizeof obj, "fran.obj");
    f = fopen(obj, "w");
    assert_non_null(f);
    fprintf(f, "mtllib fran.mtl\n");
    for (i = 0; i < m.nvertices; i++)
        fprintf(f, "v %.17g %.17g %.17g\nvt %.17g %.17g\n", m.positions[i][0], m.positions[i][1],
                m.positions[i][2], m.texcoords[i][0], m.texcoords[i][1]);
    fprintf(f, "usemtl skin\n");
    for (i = 0; i < m.ntriangles; i++)
        fprintf(f, "f %u/%u %u/%u %u/%u\n", m.triangles[i][0] + 1, m.triangles[i][0] + 1,
                m.triangles[i][1] + 1, m.triangles[i][1] + 1, m.triangles[i][2] + 1, m.triangles[i][2] + 1);
    assert_int_equal(fclose(f), 0);
    memset(&o, 0, sizeof o);
    o.legacy = 1;
    o.rows = 49;
    o.cols = 45;
    o.quiet = 1;
    a = tool_import(obj, &o, &info);
    assert_non_null(a);
    assert_int_equal(info.texture_source, TOOL_TEXTURE_MATERIAL);
    assert_string_equal(info.material, "skin");
    assert_string_equal(info.texture, jpg);
    assert_int_equal(info.texture_width, png.width);
    o.texture = jpg;
    b = tool_import("data/fran/fran_cut.vtk", &o, &info);
    assert_non_null(b);
    assert_int_equal(info.texture_source, TOOL_TEXTURE_OPTION);
    assert_true(a->has_color && b->has_color);
    for (i = 0; i < a->rows * a->cols; i++) {
        assert_int_equal(a->valid[i], b->valid[i]);
        for (k = 0; a->valid[i] && k < 3; k++)
            assert_near(a->rgb[i][k], b->rgb[i][k], 1e-6);
    }
    free(a);
    free(b);
    tool_free_mesh(&m);
    tool_image_free(&png);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(png_reads_exactly_as_written),
        cmocka_unit_test(jpeg_reads_as_the_same_picture_within_jpeg_tolerance),
        cmocka_unit_test(images_are_told_apart_by_their_bytes),
        cmocka_unit_test(large_png_is_shrunk_on_read_to_block_means),
        cmocka_unit_test(large_jpeg_is_scaled_on_read),
        cmocka_unit_test(sampling_at_non_finite_coordinates_stays_in_the_image),
        cmocka_unit_test(fran_imports_with_a_jpeg_texture_as_with_its_png),
        cmocka_unit_test(fran_obj_follows_its_material_to_a_jpeg),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
