/* tools/render_job.c — the render job of `render`, `animate` and `demo`: the options of a
 * picture, loading what they name (mask texture, scan), drawing, and encoding and writing
 * PNG / OpenEXR files through a temporary file. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "files.h"
#include "image.h"
#include "render_job.h"
#include "tool.h"

/* ---- options ------------------------------------------------------------------------ */

void render_opts_init(render_opts *o)
{
    memset(o, 0, sizeof *o);
    o->width = o->height = FSP_RENDER_DEFAULT_SIZE;
    o->samples = FSP_RENDER_DEFAULT_SAMPLES;
    o->depth = 8;
    o->compression = -1;
}

void render_opts_help(FILE *f)
{
    fprintf(f,
            "  -o PATH               output (.png or .exr; animate: a pattern like face_%%04d.png)\n"
            "  --expr NAME           pose an expression (neutral, friendly, angry, sad, ...)\n"
            "  --au ID=W,ID=W        pose action units with intensities\n"
            "  --au-table FILE       the AU table (default: the built-in one)\n"
            "  --view NAME           front (default), three-quarter or profile\n"
            "  --yaw D, --pitch D    camera angles in degrees (override --view)\n"
            "  --size WxH            image size, 1..16384 a side (default 512x512)\n"
            "  --samples N           samples per pixel, 1..16 (default 4; at most what the driver\n"
            "                        offers; 1 turns anti-aliasing off)\n"
            "  --tess NUxNW          tessellation of the mask (default 61x79)\n"
            "  --texture IMG         PNG or JPEG colour texture (default: the mask's own, if any)\n"
            "  --no-texture          plain skin colour\n"
            "  --no-holes            do not cut eyes and mouth out\n"
            "  --net                 overlay the control net\n"
            "  --scan SCAN.fsg       draw this range grid as a shaded surface instead of the mask\n"
            "  --background RRGGBBAA background colour (default 00000000, transparent)\n"
            "  --depth 8|16          PNG bits per channel (default 8)\n"
            "  --compression N       PNG zlib level 0..9 (default 1: fast)\n"
            "  --quiet               (animate) no progress bar\n"
            "  --timing              (animate) print the time per stage on stderr\n"
            "  --no-overlap          (animate) encode each frame before drawing the next\n");
}

static int parse_pair(const char *s, long lo, long hi, int *a, int *b)
{
    char buf[64], *x;
    long va, vb;
    if (strlen(s) >= sizeof buf)
        return -1;
    strcpy(buf, s);
    x = strchr(buf, 'x');
    if (!x)
        return -1;
    *x = '\0';
    if (tool_parse_int(buf, lo, hi, &va) || tool_parse_int(x + 1, lo, hi, &vb))
        return -1;
    *a = (int)va;
    *b = (int)vb;
    return 0;
}

static int hexval(int c)
{
    return c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10
         : c >= 'A' && c <= 'F' ? c - 'A' + 10 : -1;
}

static int parse_color(const char *s, float rgba[4])
{
    size_t n = strlen(s), i;
    int v[8];
    if (n > 0 && s[0] == '#') {
        s++;
        n--;
    }
    if (n != 6 && n != 8)
        return -1;
    for (i = 0; i < n; i++)
        if ((v[i] = hexval(s[i])) < 0)
            return -1;
    for (i = 0; i < 4; i++)
        rgba[i] = i * 2 < n ? (float)(v[2 * i] * 16 + v[2 * i + 1]) / 255.0f : 1.0f;
    return 0;
}

int render_opts_parse(render_opts *o, int argc, char **argv, int *i)
{
    const char *a = argv[*i];
    const char *v = *i + 1 < argc ? argv[*i + 1] : NULL;
    long n;
    double d;
    static const char *const with_value[] = { "-o", "--expr", "--au", "--view", "--yaw",
                                              "--pitch", "--size", "--samples", "--tess",
                                              "--texture", "--scan", "--background", "--depth",
                                              "--compression", "--frames", "--au-table",
                                              NULL };
    size_t k;
    for (k = 0; with_value[k]; k++)
        if (!strcmp(a, with_value[k])) {
            if (!v) {
                tool_error("%s needs a value", a);
                return -1;
            }
            (*i)++;
            break;
        }
    if (!strcmp(a, "-o")) {
        o->out = v;
    } else if (!strcmp(a, "--expr")) {
        o->pose.expr = v;
    } else if (!strcmp(a, "--au")) {
        o->pose.au = v;
    } else if (!strcmp(a, "--au-table")) {
        o->pose.table = v;
    } else if (!strcmp(a, "--view")) {
        fsp_real y, p;
        if (fsp_camera_view(&y, &p, v) != FSP_OK) {
            tool_error("--view: unknown view '%s' (expected front, three-quarter or profile)", v);
            return -1;
        }
        o->view = v;
        o->yaw = y;
        o->pitch = p;
    } else if (!strcmp(a, "--yaw") || !strcmp(a, "--pitch")) {
        if (tool_parse_real(v, &d) || fabs(d) > 360) {
            tool_error("%s: '%s' is not an angle in degrees (-360..360)", a, v);
            return -1;
        }
        if (a[2] == 'y')
            o->yaw = d;
        else
            o->pitch = d;
    } else if (!strcmp(a, "--size")) {
        if (parse_pair(v, 1, FSP_RENDER_MAX_SIZE, &o->width, &o->height)) {
            tool_error("--size: '%s': expected WxH with each side 1..%d", v, FSP_RENDER_MAX_SIZE);
            return -1;
        }
    } else if (!strcmp(a, "--samples")) {
        if (tool_parse_int(v, 1, 16, &n)) {
            tool_error("--samples: '%s': expected 1..16", v);
            return -1;
        }
        o->samples = (int)n;
    } else if (!strcmp(a, "--tess")) {
        if (parse_pair(v, 2, 1024, &o->nu, &o->nw)) {
            tool_error("--tess: '%s': expected NUxNW with each 2..1024", v);
            return -1;
        }
    } else if (!strcmp(a, "--texture")) {
        o->texture = v;
    } else if (!strcmp(a, "--no-texture")) {
        o->no_texture = 1;
    } else if (!strcmp(a, "--no-holes")) {
        o->no_holes = 1;
    } else if (!strcmp(a, "--net")) {
        o->net = 1;
    } else if (!strcmp(a, "--scan")) {
        o->scan = v;
    } else if (!strcmp(a, "--background")) {
        if (parse_color(v, o->background)) {
            tool_error("--background: '%s': expected RRGGBBAA (hex)", v);
            return -1;
        }
    } else if (!strcmp(a, "--depth")) {
        if (tool_parse_int(v, 8, 16, &n) || (n != 8 && n != 16)) {
            tool_error("--depth: '%s': expected 8 or 16", v);
            return -1;
        }
        o->depth = (int)n;
    } else if (!strcmp(a, "--compression")) {
        if (tool_parse_int(v, 0, 9, &n)) {
            tool_error("--compression: '%s': expected a zlib level 0..9", v);
            return -1;
        }
        o->compression = (int)n;
    } else if (!strcmp(a, "--frames")) {
        o->frames = v;
    } else if (!strcmp(a, "--exr")) {
        o->exr = 1;
    } else if (!strcmp(a, "--quiet") || !strcmp(a, "-q")) {
        o->quiet = 1;
    } else if (!strcmp(a, "--timing")) {
        o->timing = 1;
    } else if (!strcmp(a, "--no-overlap")) {
        o->no_overlap = 1;
    } else {
        return 0;
    }
    return 1;
}

/* ---- loading ------------------------------------------------------------------------ */

int render_ends_with(const char *s, const char *suffix)
{
    size_t a = strlen(s), b = strlen(suffix);
    return a >= b && !strcasecmp(s + a - b, suffix);
}

/* Loads a PNG or JPEG texture; of_mask says the path came from the mask file, not
 * --texture. A texture that cannot be read is an error either way (export does the same). */
static int load_texture(render_job *j, const char *path, int of_mask)
{
    tool_image img;
    if (tool_image_read(&img, path) != 0) {
        if (of_mask)
            tool_error("%s: the mask's texture cannot be read; give --no-texture to render "
                       "without it", path);
        return -1;
    }
    j->tex = img.rgba;
    j->tex_w = img.width;
    j->tex_h = img.height;
    return 0;
}

/* The pixels an output name asks for (.png: 8 or 16 bits by depth, .exr: float); prints
 * and returns -1 for any other name. kind may be NULL. */
int render_out_kind(const char *out, int depth, fsp_pixel_kind *kind)
{
    fsp_pixel_kind k;
    if (render_ends_with(out, ".exr"))
        k = FSP_PIXEL_F32;
    else if (render_ends_with(out, ".png"))
        k = depth == 16 ? FSP_PIXEL_U16 : FSP_PIXEL_U8;
    else {
        tool_error("%s: the output name must end in .png or .exr", out);
        return -1;
    }
    if (kind)
        *kind = k;
    return 0;
}

int render_job_init(render_job *j, const render_opts *o, const fsp_mask *base,
                    const char *mask_dir)
{
    fsp_renderer_desc rd;
    fsp_diag diag;
    fsp_result r;
    memset(j, 0, sizeof *j);
    j->o = *o;
    j->base = *base;
    if (!o->out) {
        tool_error("no output: give -o PATH");
        return -1;
    }
    if (render_out_kind(o->out, o->depth, &j->kind))
        return -1;
    r = fsp_camera_frame_mask(&j->camera, base);
    if (r != FSP_OK) {
        tool_error("mask: cannot frame it: %s", fsp_result_string(r));
        return -1;
    }
    j->camera.yaw = o->yaw;
    j->camera.pitch = o->pitch;
    if (o->texture && !o->no_texture) {
        if (load_texture(j, o->texture, 0))
            goto fail;
    } else if (base->texture[0] && !o->no_texture) {
        char path[4096];
        if (base->texture[0] == '/' || !mask_dir || !mask_dir[0])
            snprintf(path, sizeof path, "%s", base->texture);
        else
            snprintf(path, sizeof path, "%s/%s", mask_dir, base->texture);
        if (load_texture(j, path, 1))
            goto fail;
    }
    if (o->scan) {
        if (!(j->scan = tool_load_scan(o->scan)))
            goto fail;
    }
    memset(&rd, 0, sizeof rd);
    memset(&diag, 0, sizeof diag);
    rd.width = o->width;
    rd.height = o->height;
    rd.samples = o->samples;
    rd.pixels = j->kind;
    r = fsp_renderer_create(&j->r, &rd, &diag);
    if (r != FSP_OK) {
        tool_error("renderer: %s: %s (%s)", diag.field, diag.message, fsp_result_string(r));
        goto fail;
    }
    if (j->tex)
        fsp_renderer_set_texture(j->r, j->tex, j->tex_w, j->tex_h);
    return 0;
fail:
    render_job_free(j);
    return -1;
}

int render_job_set_texture(render_job *j, const unsigned char *rgba, int w, int h)
{
    size_t n = (size_t)w * (size_t)h * 4;
    unsigned char *t = malloc(n);
    if (!t) {
        tool_error("out of memory");
        return -1;
    }
    memcpy(t, rgba, n);
    free(j->tex);
    j->tex = t;
    j->tex_w = w;
    j->tex_h = h;
    fsp_renderer_set_texture(j->r, j->tex, w, h);
    return 0;
}

void render_job_free(render_job *j)
{
    fsp_renderer_destroy(j->r);
    free(j->tex);
    free(j->scan);
    j->r = NULL;
    j->tex = NULL;
    j->scan = NULL;
}

/* ---- drawing and writing ------------------------------------------------------------ */

int render_image_alloc(fsp_image *img, int w, int h, fsp_pixel_kind kind)
{
    img->width = w;
    img->height = h;
    img->kind = kind;
    img->rgba = malloc(fsp_image_bytes(w, h, kind));
    img->z = kind == FSP_PIXEL_F32 ? malloc((size_t)w * (size_t)h * sizeof(float)) : NULL;
    if (!img->rgba || (kind == FSP_PIXEL_F32 && !img->z)) {
        free(img->rgba);
        free(img->z);
        tool_error("out of memory for a %dx%d image", w, h);
        return -1;
    }
    return 0;
}

int render_job_draw_into(render_job *j, const fsp_mask *posed, int scan_only, fsp_image *img,
                         fsp_render_times *t)
{
    fsp_scene sc;
    fsp_diag diag;
    fsp_result r;
    memset(&sc, 0, sizeof sc);
    memset(&diag, 0, sizeof diag);
    sc.mask = posed;
    sc.nu = j->o.nu;
    sc.nw = j->o.nw;
    sc.no_holes = j->o.no_holes;
    sc.textured = j->tex != NULL;
    sc.net = j->o.net;
    sc.scan = j->scan;
    sc.scan_only = scan_only || j->scan != NULL;
    memcpy(sc.background, j->o.background, sizeof sc.background);
    sc.camera = j->camera;
    r = fsp_renderer_draw(j->r, &sc, t, &diag);
    if (r == FSP_OK)
        r = fsp_renderer_read(j->r, img, t);
    if (r != FSP_OK) {
        tool_error("render: %s%s%s (%s)", diag.field, diag.field[0] ? ": " : "", diag.message,
                   fsp_result_string(r));
        return -1;
    }
    return 0;
}

int render_job_draw(render_job *j, const fsp_mask *posed, int scan_only, fsp_image *img,
                    fsp_render_times *t)
{
    if (render_image_alloc(img, j->o.width, j->o.height, j->kind))
        return -1;
    if (render_job_draw_into(j, posed, scan_only, img, t)) {
        free(img->rgba);
        free(img->z);
        return -1;
    }
    return 0;
}

int render_encode(tool_membuf *m, const fsp_image *img, int compression, const char *path)
{
    fsp_diag diag;
    fsp_result r;
    fsp_png_desc pd;
    memset(&diag, 0, sizeof diag);
    m->len = 0;
    if (img->kind == FSP_PIXEL_F32) {
        r = fsp_exr_encode(img, tool_membuf_sink, m, &diag);
    } else {
        pd.compression = compression;
        r = fsp_png_encode(img, &pd, tool_membuf_sink, m, &diag);
    }
    if (r != FSP_OK) {
        tool_error("%s: encoding failed: %s (%s)", path, diag.message, fsp_result_string(r));
        return -1;
    }
    return 0;
}

int render_write_file(const char *path, const tool_membuf *m)
{
    tool_out out;
    if (tool_out_open(&out, path))
        return -1;
    if (fwrite(m->data, 1, m->len, out.f) != m->len) {
        tool_error("%s: %s", path, strerror(errno));
        tool_out_abort(&out);
        return -1;
    }
    return tool_out_commit(&out);
}

int render_write_image(const char *path, const fsp_image *img, int compression)
{
    tool_membuf m = { NULL, 0, 0 };
    int rc = render_encode(&m, img, compression, path);
    if (rc == 0)
        rc = render_write_file(path, &m);
    tool_membuf_free(&m);
    return rc;
}

int render_job_still(render_job *j)
{
    fsp_mask posed;
    fsp_image img;
    int rc;
    if (render_pose_apply(&posed, &j->base, &j->o.pose))
        return -1;
    if (render_job_draw(j, &posed, 0, &img, NULL))
        return -1;
    rc = render_write_image(j->o.out, &img, j->o.compression);
    free(img.rgba);
    free(img.z);
    return rc;
}
