/* tools/features/image.c — images for the tools: PNG and JPEG reading (shrunk on read when
 * large), sampling, the scan as a texture. */
#include <math.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <png.h>
#include <turbojpeg.h>

#include "facespline/render.h"
#include "image.h"
#include "tool.h"

/* ---- shrinking by an integer factor, a row at a time ---- */

/* Sums of k x k blocks of an RGBA8 image w x h fed row by row into out (ow x oh). */
typedef struct shrinker {
    int w, h, k, ow, oh;
    uint32_t *sum;      /* ow * 4 */
    unsigned char *out; /* ow * oh * 4 */
} shrinker;

static int shrinker_init(shrinker *s, int w, int h, int k)
{
    s->w = w;
    s->h = h;
    s->k = k;
    s->ow = (w + k - 1) / k;
    s->oh = (h + k - 1) / k;
    s->sum = calloc((size_t)s->ow * 4, sizeof *s->sum);
    s->out = malloc((size_t)s->ow * (size_t)s->oh * 4);
    if (!s->sum || !s->out) {
        free(s->sum);
        free(s->out);
        s->sum = NULL;
        s->out = NULL;
        return -1;
    }
    return 0;
}

/* Row y (0..h-1, in order) of RGBA8 pixels. */
static void shrinker_row(shrinker *s, int y, const unsigned char *row)
{
    int x, c, k = s->k;
    for (x = 0; x < s->w; x++)
        for (c = 0; c < 4; c++)
            s->sum[(x / k) * 4 + c] += row[4 * x + c];
    if (y % k == k - 1 || y == s->h - 1) {
        int bh = y % k + 1, o;
        unsigned char *dst = s->out + (size_t)(y / k) * (size_t)s->ow * 4;
        for (o = 0; o < s->ow; o++) {
            int bw = o == s->ow - 1 ? s->w - o * k : k;
            uint32_t n = (uint32_t)(bw * bh);
            for (c = 0; c < 4; c++)
                dst[4 * o + c] = (unsigned char)((s->sum[4 * o + c] + n / 2) / n);
        }
        memset(s->sum, 0, (size_t)s->ow * 4 * sizeof *s->sum);
    }
}

/* The smallest factor that brings w x h within TOOL_IMAGE_MAX_SIDE on a side. */
static int shrink_factor(int w, int h)
{
    int m = w > h ? w : h;
    return (m + TOOL_IMAGE_MAX_SIDE - 1) / TOOL_IMAGE_MAX_SIDE;
}

/* ---- PNG ---- */

static uint32_t be32(const unsigned char *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

typedef struct png_ctx {
    const unsigned char *data;
    size_t len, at;
    char message[200];
    unsigned char *row;
    shrinker s;
} png_ctx;

static void png_ctx_error(png_structp p, png_const_charp msg)
{
    png_ctx *c = png_get_error_ptr(p);
    snprintf(c->message, sizeof c->message, "%s", msg);
    png_longjmp(p, 1);
}

static void png_ctx_warning(png_structp p, png_const_charp msg)
{
    (void)p;
    (void)msg;
}

static void png_ctx_read(png_structp p, png_bytep out, png_size_t n)
{
    png_ctx *c = png_get_io_ptr(p);
    if (n > c->len - c->at)
        png_error(p, "the file ends early");
    memcpy(out, c->data + c->at, n);
    c->at += n;
}

/* A PNG too large to keep whole, read row by row into a shrinker; NULL with c->message. */
static int png_read_shrunk(png_ctx *c, int w, int h)
{
    png_structp p = png_create_read_struct(PNG_LIBPNG_VER_STRING, c, png_ctx_error,
                                           png_ctx_warning);
    png_infop info = p ? png_create_info_struct(p) : NULL;
    int y;
    if (!p || !info) {
        png_destroy_read_struct(&p, NULL, NULL);
        snprintf(c->message, sizeof c->message, "out of memory");
        return -1;
    }
    if (setjmp(png_jmpbuf(p))) {
        png_destroy_read_struct(&p, &info, NULL);
        return -1;
    }
    png_set_read_fn(p, c, png_ctx_read);
    png_read_info(p, info);
    if (png_get_interlace_type(p, info) != PNG_INTERLACE_NONE)
        png_error(p, "an interlaced PNG larger than 4096 pixels on a side would have to be "
                     "decoded whole; save it without interlacing");
    png_set_expand(p);
    png_set_strip_16(p);
    png_set_gray_to_rgb(p);
    png_set_add_alpha(p, 0xff, PNG_FILLER_AFTER);
    png_read_update_info(p, info);
    if (png_get_rowbytes(p, info) != (size_t)w * 4)
        png_error(p, "unexpected row layout");
    c->row = malloc((size_t)w * 4);
    if (!c->row || shrinker_init(&c->s, w, h, shrink_factor(w, h)) != 0)
        png_error(p, "out of memory");
    for (y = 0; y < h; y++) {
        png_read_row(p, c->row, NULL);
        shrinker_row(&c->s, y, c->row);
    }
    png_destroy_read_struct(&p, &info, NULL);
    return 0;
}

static int read_png(tool_image *img, const unsigned char *buf, size_t len, const char *path)
{
    fsp_diag diag = { 0, 0, -1, "", "" };
    png_ctx c;
    uint32_t w, h;
    fsp_result r;
    /* IHDR is the first chunk: its width and height say whether the image fits whole. */
    if (len >= 29 && !memcmp(buf + 12, "IHDR", 4)) {
        w = be32(buf + 16);
        h = be32(buf + 20);
        if (w >= 1 && h >= 1 && w <= FSP_RENDER_MAX_SIZE && h <= FSP_RENDER_MAX_SIZE &&
            (w > TOOL_IMAGE_MAX_SIDE || h > TOOL_IMAGE_MAX_SIDE)) {
            memset(&c, 0, sizeof c);
            c.data = buf;
            c.len = len;
            if (png_read_shrunk(&c, (int)w, (int)h) != 0) {
                free(c.row);
                free(c.s.sum);
                free(c.s.out);
                tool_error("%s: cannot read as PNG: %s", path, c.message);
                return -1;
            }
            free(c.row);
            free(c.s.sum);
            img->rgba = c.s.out;
            img->width = c.s.ow;
            img->height = c.s.oh;
            img->file_width = (int)w;
            img->file_height = (int)h;
            return 0;
        }
    }
    r = fsp_png_decode(&img->rgba, &img->width, &img->height, buf, len, &diag);
    if (r != FSP_OK) {
        tool_error("%s: cannot read as PNG: %s", path, diag.message[0] ? diag.message : fsp_result_string(r));
        img->rgba = NULL;
        return -1;
    }
    img->file_width = img->width;
    img->file_height = img->height;
    return 0;
}

/* ---- JPEG ---- */

static int read_jpeg(tool_image *img, const unsigned char *buf, size_t len, const char *path)
{
    tjhandle tj = tjInitDecompress();
    int w, h, sub, space, nf, i, sw, sh, k, y;
    tjscalingfactor *sf, best = { 1, 1 };
    unsigned char *full = NULL;
    shrinker s;
    if (!tj) {
        tool_error("%s: cannot read as JPEG: %s", path, tjGetErrorStr2(NULL));
        return -1;
    }
    if (len > 0xffffffffu || tjDecompressHeader3(tj, buf, (unsigned long)len, &w, &h, &sub, &space) != 0) {
        tool_error("%s: cannot read as JPEG: %s", path, tjGetErrorStr2(tj));
        goto fail;
    }
    if (w < 1 || h < 1 || w > FSP_RENDER_MAX_SIZE || h > FSP_RENDER_MAX_SIZE) {
        tool_error("%s: cannot read as JPEG: %dx%d: larger than %d on a side", path, w, h,
                   FSP_RENDER_MAX_SIZE);
        goto fail;
    }
    /* The decoder's own scaling (the DCT's 1/2, 1/4, 1/8) is free and filters well: take
     * the mildest one that brings the image within the kept size. */
    sf = tjGetScalingFactors(&nf);
    for (i = 0; sf && i < nf; i++) {
        if (sf[i].num > sf[i].denom)
            continue;
        if (TJSCALED(w, sf[i]) <= TOOL_IMAGE_MAX_SIDE && TJSCALED(h, sf[i]) <= TOOL_IMAGE_MAX_SIDE &&
            (best.num * sf[i].denom < sf[i].num * best.denom ||
             TJSCALED(w, best) > TOOL_IMAGE_MAX_SIDE || TJSCALED(h, best) > TOOL_IMAGE_MAX_SIDE))
            best = sf[i];
    }
    sw = TJSCALED(w, best);
    sh = TJSCALED(h, best);
    full = malloc((size_t)sw * (size_t)sh * 4);
    if (!full) {
        tool_error("%s: cannot read as JPEG: out of memory", path);
        goto fail;
    }
    /* A warning (a truncated or damaged file) stops the decoder: it is refused, as a
     * damaged PNG is. */
    if (tjDecompress2(tj, buf, (unsigned long)len, full, sw, 0, sh, TJPF_RGBA,
                      TJFLAG_STOPONWARNING) != 0) {
        tool_error("%s: cannot read as JPEG: %s", path, tjGetErrorStr2(tj));
        goto fail;
    }
    tjDestroy(tj);
    k = shrink_factor(sw, sh);
    if (k > 1) {
        if (shrinker_init(&s, sw, sh, k) != 0) {
            tool_error("%s: cannot read as JPEG: out of memory", path);
            free(full);
            return -1;
        }
        for (y = 0; y < sh; y++)
            shrinker_row(&s, y, full + (size_t)y * (size_t)sw * 4);
        free(full);
        free(s.sum);
        full = s.out;
        sw = s.ow;
        sh = s.oh;
    }
    img->rgba = full;
    img->width = sw;
    img->height = sh;
    img->file_width = w;
    img->file_height = h;
    return 0;
fail:
    free(full);
    tjDestroy(tj);
    return -1;
}

int tool_image_read(tool_image *img, const char *path)
{
    static const unsigned char png_magic[8] = { 0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n' };
    size_t len;
    unsigned char *buf = (unsigned char *)tool_read_file_max(path, &len, TOOL_MAX_SMALL_FILE);
    int rc;
    memset(img, 0, sizeof *img);
    if (!buf)
        return -1;
    if (len >= 8 && !memcmp(buf, png_magic, 8)) {
        rc = read_png(img, buf, len, path);
    } else if (len >= 3 && buf[0] == 0xff && buf[1] == 0xd8 && buf[2] == 0xff) {
        rc = read_jpeg(img, buf, len, path);
    } else {
        tool_error("%s: not a PNG or JPEG image (its first bytes are neither's signature)", path);
        rc = -1;
    }
    free(buf);
    return rc;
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

/* v clamped to [0, hi]; NaN to 0. */
static double clamp_coord(double v, double hi)
{
    if (!(v > 0))
        return 0;
    return v > hi ? hi : v;
}

void tool_image_sample(const tool_image *img, double s, double t, float rgb[3])
{
    double x, y, fx, fy;
    int x0, y0, x1, y1, c;
    /* NaN samples at 0; +-inf are clamped below like any far coordinate (s * 0 would
     * make a NaN of them on a one-pixel image, hence the clamp of s and t first). */
    s = clamp_coord(s, 1.0);
    t = clamp_coord(t, 1.0);
    x = clamp_coord(s * (img->width - 1), img->width - 1);
    y = clamp_coord((1.0 - t) * (img->height - 1), img->height - 1);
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
