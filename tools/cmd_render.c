/* tools/cmd_render.c — facerender render and animate: the options they share, loading what
 * they name, drawing, and writing PNG / OpenEXR files through a temporary file. `animate`
 * overlaps the encoding and writing of frame n (a second thread) with the drawing of
 * frame n + 1; the bytes of every file depend on its frame only. */
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "files.h"
#include "render_job.h"
#include "tool.h"

/* Mesa's OSMesa keeps a small framebuffer record per context after OSMesaDestroyContext;
 * under LeakSanitizer (make check's second pass) leaks allocated inside libOSMesa, and only
 * those, are ignored. */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void)
{
    return "leak:libOSMesa.so\n";
}
const char *__lsan_default_options(void);
const char *__lsan_default_options(void)
{
    return "print_suppressions=0";
}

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
            "  --texture IMG         PNG colour texture (default: the mask's own, if any)\n"
            "  --no-texture          plain skin colour\n"
            "  --no-holes            do not cut eyes and mouth out\n"
            "  --net                 overlay the control net\n"
            "  --scan SCAN.fsg       draw this range grid as a shaded surface instead of the mask\n"
            "  --background RRGGBBAA background colour (default 00000000, transparent)\n"
            "  --depth 8|16          PNG bits per channel (default 8)\n"
            "  --compression N       PNG zlib level 0..9 (default 1: fast)\n"
            "  --quiet               no progress bar\n"
            "  --timing              print the time per stage on stderr\n"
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

static int ends_with(const char *s, const char *suffix)
{
    size_t a = strlen(s), b = strlen(suffix);
    return a >= b && !strcmp(s + a - b, suffix);
}

/* Loads a PNG texture; of_mask says the path came from the mask file, not --texture. A
 * texture that cannot be read is an error either way (export does the same). */
static int load_texture(render_job *j, const char *path, int of_mask)
{
    size_t len;
    char *buf = tool_read_file_max(path, &len, TOOL_MAX_SMALL_FILE);
    fsp_diag diag;
    fsp_result r;
    if (!buf) {
        if (of_mask)
            tool_error("%s: the mask's texture cannot be read; give --no-texture to render "
                       "without it", path);
        return -1;
    }
    memset(&diag, 0, sizeof diag);
    r = fsp_png_decode(&j->tex, &j->tex_w, &j->tex_h, buf, len, &diag);
    free(buf);
    if (r != FSP_OK) {
        tool_error("%s: not a readable PNG texture: %s", path, diag.message);
        return -1;
    }
    return 0;
}

/* The pixels an output name asks for (.png: 8 or 16 bits by depth, .exr: float); prints
 * and returns -1 for any other name. kind may be NULL. */
static int out_kind(const char *out, int depth, fsp_pixel_kind *kind)
{
    fsp_pixel_kind k;
    if (ends_with(out, ".exr") || ends_with(out, ".EXR"))
        k = FSP_PIXEL_F32;
    else if (ends_with(out, ".png") || ends_with(out, ".PNG"))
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
    if (out_kind(o->out, o->depth, &j->kind))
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

static int image_alloc(fsp_image *img, int w, int h, fsp_pixel_kind kind)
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

static int draw_into(render_job *j, const fsp_mask *posed, int scan_only, fsp_image *img,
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
    if (image_alloc(img, j->o.width, j->o.height, j->kind))
        return -1;
    if (draw_into(j, posed, scan_only, img, t)) {
        free(img->rgba);
        free(img->z);
        return -1;
    }
    return 0;
}

typedef struct membuf {
    char *data;
    size_t len, cap;
} membuf;

static int membuf_sink(void *user, const char *data, size_t len)
{
    membuf *m = user;
    if (m->len + len > m->cap) {
        size_t cap = m->cap ? m->cap : 1u << 20;
        char *nd;
        while (cap < m->len + len)
            cap *= 2;
        nd = realloc(m->data, cap);
        if (!nd)
            return -1;
        m->data = nd;
        m->cap = cap;
    }
    memcpy(m->data + m->len, data, len);
    m->len += len;
    return 0;
}

static int encode(membuf *m, const fsp_image *img, int compression, const char *path)
{
    fsp_diag diag;
    fsp_result r;
    fsp_png_desc pd;
    memset(&diag, 0, sizeof diag);
    m->len = 0;
    if (img->kind == FSP_PIXEL_F32) {
        r = fsp_exr_encode(img, membuf_sink, m, &diag);
    } else {
        pd.compression = compression;
        r = fsp_png_encode(img, &pd, membuf_sink, m, &diag);
    }
    if (r != FSP_OK) {
        tool_error("%s: encoding failed: %s (%s)", path, diag.message, fsp_result_string(r));
        return -1;
    }
    return 0;
}

static int write_file(const char *path, const membuf *m)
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
    membuf m = { NULL, 0, 0 };
    int rc = encode(&m, img, compression, path);
    if (rc == 0)
        rc = write_file(path, &m);
    free(m.data);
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

/* ---- animate: frame names and the encoder thread ------------------------------------- */

/* The widest frame number a pattern may ask for (%064d): wider ones would only make names
 * longer than a file system takes, and the width must fit in an int. */
#define PATTERN_MAX_WIDTH 64

/* Checks that pattern holds exactly one %d conversion (flags 0 and a width up to
 * PATTERN_MAX_WIDTH allowed) and only %% otherwise; prints why not. */
static int pattern_check(const char *pattern)
{
    const char *p;
    int conv = 0, bad = 0;
    for (p = pattern; *p; p++) {
        const char *digits;
        if (*p != '%')
            continue;
        p++;
        if (*p == '%')
            continue;
        while (*p == '0')
            p++;
        digits = p;
        while (*p >= '0' && *p <= '9')
            p++;
        if (p - digits > 2 || (p > digits && atoi(digits) > PATTERN_MAX_WIDTH)) {
            tool_error("%s: the frame number's width %.*s is above %d", pattern,
                       (int)(p - digits), digits, PATTERN_MAX_WIDTH);
            return -1;
        }
        if (*p != 'd') {
            bad = 1;
            break;
        }
        conv++;
    }
    if (bad || conv != 1) {
        tool_error("%s: the frame pattern needs exactly one %%d (like face_%%04d.png)", pattern);
        return -1;
    }
    return 0;
}

/* The file name of frame n: the pattern with its conversion expanded. */
static void pattern_name(char *out, size_t cap, const char *p, int n)
{
    size_t o = 0;
    for (; *p && o + 1 < cap; p++) {
        int zero = 0, width = 0;
        char num[32];
        int len, k;
        if (*p != '%') {
            out[o++] = *p;
            continue;
        }
        p++;
        if (*p == '%') {
            out[o++] = '%';
            continue;
        }
        while (*p == '0') {
            zero = 1;
            p++;
        }
        while (*p >= '0' && *p <= '9') {
            if (width <= PATTERN_MAX_WIDTH)
                width = width * 10 + (*p - '0');
            p++;
        }
        len = snprintf(num, sizeof num, "%d", n);
        for (k = len; k < width && o + 1 < cap; k++)
            out[o++] = zero ? '0' : ' ';
        for (k = 0; k < len && o + 1 < cap; k++)
            out[o++] = num[k];
    }
    out[o] = '\0';
}

typedef struct encoder {
    pthread_mutex_t mu;
    pthread_cond_t cv;
    fsp_image img[2];
    int frame[2];
    int busy[2];
    int quit, failed;
    const char *pattern;
    int compression;
    double t_encode, t_write;
    int written;
} encoder;

static void *encoder_main(void *arg)
{
    encoder *e = arg;
    membuf m = { NULL, 0, 0 };
    int next = 0;
    for (;;) {
        char path[4096];
        double t0, t1;
        int rc;
        pthread_mutex_lock(&e->mu);
        while (!e->busy[next] && !e->quit)
            pthread_cond_wait(&e->cv, &e->mu);
        if (!e->busy[next]) {
            pthread_mutex_unlock(&e->mu);
            break;
        }
        pthread_mutex_unlock(&e->mu);
        pattern_name(path, sizeof path, e->pattern, e->frame[next]);
        t0 = tool_now();
        rc = encode(&m, &e->img[next], e->compression, path);
        t1 = tool_now();
        if (rc == 0)
            rc = write_file(path, &m);
        pthread_mutex_lock(&e->mu);
        e->t_encode += t1 - t0;
        e->t_write += tool_now() - t1;
        e->busy[next] = 0;
        if (rc)
            e->failed = 1;
        else
            e->written++;
        pthread_cond_broadcast(&e->cv);
        pthread_mutex_unlock(&e->mu);
        if (rc)
            break;
        next ^= 1;
    }
    free(m.data);
    return NULL;
}

int render_job_animate(render_job *j, const render_seq *seq, int first, int last)
{
    encoder e;
    pthread_t th;
    tool_progress prog;
    fsp_render_times t, sum;
    double t_pose = 0, start = tool_now();
    fsp_mask *posed = malloc(sizeof *posed);
    int n, slot = 0, rc = 0, k;
    if (!posed) {
        tool_error("out of memory");
        return -1;
    }
    if (pattern_check(j->o.out)) {
        free(posed);
        return -1;
    }
    memset(&e, 0, sizeof e);
    memset(&sum, 0, sizeof sum);
    e.pattern = j->o.out;
    e.compression = j->o.compression;
    for (k = 0; k < 2; k++)
        if (image_alloc(&e.img[k], j->o.width, j->o.height, j->kind)) {
            if (k)
                free(e.img[0].rgba), free(e.img[0].z);
            free(posed);
            return -1;
        }
    pthread_mutex_init(&e.mu, NULL);
    pthread_cond_init(&e.cv, NULL);
    if (pthread_create(&th, NULL, encoder_main, &e) != 0) {
        tool_error("cannot start the encoder thread");
        rc = -1;
        goto done;
    }
    tool_progress_begin(&prog, last - first + 1, j->o.quiet);
    for (n = first; n <= last; n++) {
        double t0 = tool_now();
        int failed;
        if (render_seq_pose(seq, n, &j->o.pose, posed)) {
            rc = -1;
            break;
        }
        t_pose += tool_now() - t0;
        pthread_mutex_lock(&e.mu);
        while (e.busy[slot] && !e.failed)
            pthread_cond_wait(&e.cv, &e.mu);
        failed = e.failed;
        pthread_mutex_unlock(&e.mu);
        if (failed || draw_into(j, posed, 0, &e.img[slot], &t)) {
            rc = -1;
            break;
        }
        sum.tessellate += t.tessellate;
        sum.draw += t.draw;
        sum.read += t.read;
        pthread_mutex_lock(&e.mu);
        e.frame[slot] = n;
        e.busy[slot] = 1;
        pthread_cond_broadcast(&e.cv);
        while (j->o.no_overlap && e.busy[slot] && !e.failed)
            pthread_cond_wait(&e.cv, &e.mu);
        pthread_mutex_unlock(&e.mu);
        slot ^= 1;
        tool_progress_step(&prog, n - first + 1, "animate");
    }
    pthread_mutex_lock(&e.mu);
    e.quit = 1;
    pthread_cond_broadcast(&e.cv);
    pthread_mutex_unlock(&e.mu);
    pthread_join(th, NULL);
    tool_progress_end(&prog);
    if (e.failed)
        rc = -1;
    if (j->o.timing) {
        int frames = e.written > 0 ? e.written : 1;
        fprintf(stderr,
                "timing: %d frames in %.3f s; per frame (ms): pose+tessellate %.2f draw %.2f "
                "read %.2f encode %.2f write %.2f\n",
                e.written, tool_now() - start, 1e3 * (t_pose + sum.tessellate) / frames,
                1e3 * sum.draw / frames, 1e3 * sum.read / frames, 1e3 * e.t_encode / frames,
                1e3 * e.t_write / frames);
    }
done:
    pthread_mutex_destroy(&e.mu);
    pthread_cond_destroy(&e.cv);
    for (k = 0; k < 2; k++) {
        free(e.img[k].rgba);
        free(e.img[k].z);
    }
    free(posed);
    return rc;
}

/* ---- the commands ------------------------------------------------------------------- */

static void dir_of(char *out, size_t cap, const char *path)
{
    const char *s = strrchr(path, '/');
    size_t n = s ? (size_t)(s - path) : 0;
    if (n >= cap)
        n = cap - 1;
    memcpy(out, path, n);
    out[n] = '\0';
}

static void render_usage(FILE *f)
{
    fprintf(f, "usage: facerender render MASK.fsm -o FACE.png|FACE.exr [OPTIONS]\n\noptions:\n");
    render_opts_help(f);
}

static void animate_usage(FILE *f)
{
    fprintf(f, "usage: facerender animate MASK.fsm SEQ.fsq -o frames/face_%%04d.png [OPTIONS]\n\n"
               "options (and every option of render):\n"
               "  --frames A:B          render frames A..B only (0-based, inclusive)\n"
               "  --exr                 write OpenEXR frames (a .png pattern becomes .exr)\n");
    render_opts_help(f);
}

static int load_base(fsp_mask *m, const char *path)
{
    return tool_load_mask(m, path);
}

int cmd_render(int argc, char **argv)
{
    render_opts o;
    render_job *j;
    fsp_mask *base;
    const char *mask_path = NULL;
    char dir[4096];
    int i, rc;
    render_opts_init(&o);
    for (i = 1; i < argc; i++) {
        int k;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            render_usage(stdout);
            return TOOL_EXIT_OK;
        }
        k = render_opts_parse(&o, argc, argv, &i);
        if (k < 0)
            return TOOL_EXIT_USAGE;
        if (k > 0)
            continue;
        if (argv[i][0] == '-' || mask_path) {
            tool_error("render: unexpected argument '%s'", argv[i]);
            render_usage(stderr);
            return TOOL_EXIT_USAGE;
        }
        mask_path = argv[i];
    }
    if (!mask_path) {
        render_usage(stderr);
        return TOOL_EXIT_USAGE;
    }
    if (o.frames || o.exr) {
        tool_error("render: --frames and --exr are options of animate");
        return TOOL_EXIT_USAGE;
    }
    if (!o.out) {
        tool_error("render: no output: give -o PATH");
        return TOOL_EXIT_USAGE;
    }
    if (out_kind(o.out, o.depth, NULL))
        return TOOL_EXIT_USAGE;
    {
        const char *outs[1], *ins[4];
        outs[0] = o.out;
        ins[0] = mask_path;
        ins[1] = o.texture;
        ins[2] = o.scan;
        ins[3] = o.pose.table;
        if (tool_check_files(outs, 1, ins, 4))
            return TOOL_EXIT_USAGE;
    }
    base = malloc(sizeof *base);
    j = malloc(sizeof *j);
    if (!base || !j) {
        free(base);
        free(j);
        tool_error("out of memory");
        return TOOL_EXIT_FAIL;
    }
    dir_of(dir, sizeof dir, mask_path);
    rc = load_base(base, mask_path) || render_job_init(j, &o, base, dir);
    if (!rc) {
        rc = render_job_still(j);
        render_job_free(j);
    }
    free(base);
    free(j);
    return rc ? TOOL_EXIT_FAIL : TOOL_EXIT_OK;
}

int cmd_animate(int argc, char **argv)
{
    render_opts o;
    render_job *j;
    fsp_mask *base;
    render_seq *seq = NULL;
    const char *mask_path = NULL, *seq_path = NULL;
    char dir[4096], pattern[4096];
    int i, rc, first = 0, last = -1, frames;
    render_opts_init(&o);
    for (i = 1; i < argc; i++) {
        int k;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            animate_usage(stdout);
            return TOOL_EXIT_OK;
        }
        k = render_opts_parse(&o, argc, argv, &i);
        if (k < 0)
            return TOOL_EXIT_USAGE;
        if (k > 0)
            continue;
        if (argv[i][0] == '-' || (mask_path && seq_path)) {
            tool_error("animate: unexpected argument '%s'", argv[i]);
            animate_usage(stderr);
            return TOOL_EXIT_USAGE;
        }
        if (!mask_path)
            mask_path = argv[i];
        else
            seq_path = argv[i];
    }
    if (!seq_path || !o.out) {
        animate_usage(stderr);
        return TOOL_EXIT_USAGE;
    }
    if (strlen(o.out) + 8 >= sizeof pattern) {
        tool_error("%s: name too long", o.out);
        return TOOL_EXIT_USAGE;
    }
    strcpy(pattern, o.out);
    if (o.exr) {
        size_t n = strlen(pattern);
        if (ends_with(pattern, ".png"))
            strcpy(pattern + n - 4, ".exr");
        else if (!ends_with(pattern, ".exr"))
            strcat(pattern, ".exr");
    }
    o.out = pattern;
    if (pattern_check(pattern) || out_kind(pattern, o.depth, NULL))
        return TOOL_EXIT_USAGE;
    if (o.frames) {
        char buf[64], *colon;
        long a, b;
        if (strlen(o.frames) >= sizeof buf || !(colon = strchr(strcpy(buf, o.frames), ':'))) {
            tool_error("--frames: '%s': expected A:B", o.frames);
            return TOOL_EXIT_USAGE;
        }
        *colon = '\0';
        if (tool_parse_int(buf, 0, 100000000, &a) || tool_parse_int(colon + 1, 0, 100000000, &b) ||
            b < a) {
            tool_error("--frames: '%s': expected A:B with 0 <= A <= B", o.frames);
            return TOOL_EXIT_USAGE;
        }
        first = (int)a;
        last = (int)b;
    }
    base = malloc(sizeof *base);
    j = malloc(sizeof *j);
    if (!base || !j) {
        free(base);
        free(j);
        tool_error("out of memory");
        return TOOL_EXIT_FAIL;
    }
    dir_of(dir, sizeof dir, mask_path);
    rc = load_base(base, mask_path);
    if (!rc) {
        seq = render_seq_open(seq_path, base, o.pose.table);
        rc = seq ? 0 : -1;
    }
    if (!rc) {
        frames = render_seq_frames(seq);
        if (last < 0 || last >= frames)
            last = frames - 1; /* a scheduler's last chunk may overshoot the end */
        if (first > last) {
            tool_error("--frames: %s: the sequence has frames 0:%d", o.frames, frames - 1);
            rc = -1;
        }
    }
    if (!rc)
        rc = render_job_init(j, &o, base, dir);
    if (!rc) {
        rc = render_job_animate(j, seq, first, last);
        render_job_free(j);
    }
    if (seq)
        render_seq_close(seq);
    free(base);
    free(j);
    return rc ? TOOL_EXIT_FAIL : TOOL_EXIT_OK;
}
