/* tools/features/detect.c — the characteristic points by dlib on rendered views, or by
 * the core's geometric detector (detect.h). */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "detect.h"
#include "dlib_detect.h"
#include "files.h"
#include "facespline/render.h"
#include "tool.h"

#define VIEW_SIZE 512
#define PI 3.14159265358979323846

const char *tool_detector_name(tool_detector d)
{
    return d == TOOL_DETECTOR_DLIB ? "dlib" : d == TOOL_DETECTOR_GEOMETRIC ? "geometric" : "auto";
}

int tool_detector_parse(const char *s, tool_detector *d)
{
    if (!strcmp(s, "auto"))
        *d = TOOL_DETECTOR_AUTO;
    else if (!strcmp(s, "dlib"))
        *d = TOOL_DETECTOR_DLIB;
    else if (!strcmp(s, "geometric"))
        *d = TOOL_DETECTOR_GEOMETRIC;
    else
        return -1;
    return 0;
}

int tool_detector_have_dlib(void)
{
#ifdef FSP_HAVE_DLIB
    return 1;
#else
    return 0;
#endif
}

#define REFINE_HELP                                                                                         \
    "\n  --refine-points none|eyes|mouth|nose|all: dlib's points of these features moved on the surface "      \
    "near where dlib put them, as the geometric detector finds them (default none: better means, worse "    \
    "worsts)"

const char *tool_detector_help(void)
{
#ifdef FSP_HAVE_DLIB
    return "--detector dlib|geometric|auto: the characteristic points by dlib's 68-point model on rendered "
           "views, or by the surface's shape alone; auto (the default): dlib when its model is installed"
           REFINE_HELP;
#else
    return "--detector geometric|auto: this build has no dlib, so the characteristic points come from the "
           "surface's shape alone (the geometric detector); dlib is refused" REFINE_HELP " (no effect here)";
#endif
}

int tool_refine_parse(const char *s, int *which)
{
    static const char *const name[] = { "none", "eyes", "mouth", "nose", "all" };
    static const int set[] = { 0, TOOL_REFINE_EYES, TOOL_REFINE_MOUTH, TOOL_REFINE_NOSE,
                               TOOL_REFINE_EYES | TOOL_REFINE_MOUTH | TOOL_REFINE_NOSE };
    int k;
    for (k = 0; k < 5; k++)
        if (!strcmp(s, name[k])) {
            *which = set[k];
            return 0;
        }
    return -1;
}

static int geometric(tool_detection *out, const fsp_scan *scan, const tool_detect_opts *o, char *why,
                     size_t whylen)
{
    fsp_landmarks_detect_desc desc;
    fsp_diag diag = { 0, 0, -1, "", "" };
    size_t size = fsp_landmarks_detect_work_size(scan->rows, scan->cols);
    void *work = size ? malloc(size) : NULL;
    fsp_result r;
    memset(&desc, 0, sizeof desc);
    desc.unit = o->unit;
    desc.no_color = o->no_color;
    if (size && !work) {
        snprintf(why, whylen, "out of memory");
        return -1;
    }
    r = fsp_landmarks_detect(&out->found, scan, &desc, work, size, &diag);
    free(work);
    if (r != FSP_OK) {
        snprintf(why, whylen, "%s: %s (%s)", diag.field, diag.message, fsp_result_string(r));
        return -1;
    }
    out->used = TOOL_DETECTOR_GEOMETRIC;
    return 0;
}

#ifdef FSP_HAVE_DLIB

static double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross3(double o[3], const double a[3], const double b[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

static double norm3(double a[3])
{
    double l = sqrt(dot3(a, a));
    if (l > 0) {
        a[0] /= l;
        a[1] /= l;
        a[2] /= l;
    }
    return l;
}

/* An orthographic view: image right R (the subject's left), up U, B out of the screen
 * towards the viewer; `target` at the image centre, `radius` half the image side. */
typedef struct view {
    double R[3], U[3], B[3];
    double target[3], radius;
    double light[3]; /* in R, U, B; all 0: the renderer's, 40 degrees above B */
} view;

/* What one drawing gave: the grey picture, the depth of every pixel along -B from the
 * eye (+inf off the surface), and the colour picture for overlays. */
typedef struct shot {
    unsigned char grey[VIEW_SIZE * VIEW_SIZE];
    unsigned char rgb[VIEW_SIZE * VIEW_SIZE * 3];
    float z[VIEW_SIZE * VIEW_SIZE];
    float rgba[VIEW_SIZE * VIEW_SIZE * 4];
} shot;

static fsp_renderer *g_renderer;
static tool_dlib *g_dlib;
static char g_dlib_err[600];
static int g_dlib_tried;

static pthread_t g_loader;
static int g_loading, g_loaded, g_predrawn;
static pthread_mutex_t g_load_lock = PTHREAD_MUTEX_INITIALIZER;

static void *loader(void *unused)
{
    (void)unused;
    tool_time_mark("model: load starts");
    g_dlib = tool_dlib_open(NULL, g_dlib_err, sizeof g_dlib_err);
    tool_time_mark("model: loaded");
    pthread_mutex_lock(&g_load_lock);
    g_loaded = 1;
    pthread_mutex_unlock(&g_load_lock);
    return NULL;
}

/* 1 while the loader thread still reads the model. */
static int still_loading(void)
{
    int busy;
    if (!g_loading)
        return 0;
    pthread_mutex_lock(&g_load_lock);
    busy = !g_loaded;
    pthread_mutex_unlock(&g_load_lock);
    return busy;
}

/* The process's detector: opened on first use, or waited for when tool_detect_preload
 * started it. NULL with g_dlib_err set. */
static tool_dlib *dlib_get(void)
{
    if (g_loading) {
        tool_time_mark("model: waited for");
        pthread_join(g_loader, NULL);
        tool_time_mark("model: wait over");
        g_loading = 0;
    }
    if (!g_dlib && !g_dlib_tried) {
        g_dlib_tried = 1;
        g_dlib = tool_dlib_open(NULL, g_dlib_err, sizeof g_dlib_err);
    }
    return g_dlib;
}

static pthread_t g_warmer;
static int g_warming;

static fsp_renderer *renderer_get(char *why, size_t whylen)
{
    if (g_warming && !pthread_equal(pthread_self(), g_warmer)) {
        tool_time_mark("render: waited for");
        pthread_join(g_warmer, NULL);
        tool_time_mark("render: wait over");
        g_warming = 0;
    }
    if (!g_renderer) {
        fsp_renderer_desc d;
        fsp_diag diag = { 0, 0, -1, "", "" };
        fsp_result r;
        memset(&d, 0, sizeof d);
        d.width = d.height = VIEW_SIZE;
        d.pixels = FSP_PIXEL_F32;
        d.samples = 1; /* dlib looks at edges a pixel wide: multisampling only costs */
        r = fsp_renderer_create(&g_renderer, &d, &diag);
        if (r != FSP_OK) {
            snprintf(why, whylen, "the renderer: %s: %s (%s)", diag.field, diag.message, fsp_result_string(r));
            g_renderer = NULL;
        }
    }
    return g_renderer;
}

/* The grid's own front: about its cylinder's axis (y) towards the middle column where it
 * has one, else from the mean directions of its rows and columns. -1 when neither gives
 * a direction. */
static int front_view(view *v, const fsp_scan *s)
{
    int k;
    memset(v, 0, sizeof *v);
    if (s->has_cylinder) {
        double th = s->cylinder[2] + s->cylinder[3] * 0.5 * (s->cols - 1);
        v->U[1] = 1;
        v->B[0] = sin(th);
        v->B[2] = cos(th);
    } else {
        double down[3] = { 0, 0, 0 }, left[3] = { 0, 0, 0 };
        int r, c, R = s->rows, C = s->cols;
        for (r = R / 4; r < R - R / 4; r++)
            for (c = C / 4; c < C - C / 4; c++) {
                int i = r * C + c;
                if (r + 1 < R && s->valid[i] && s->valid[i + C])
                    for (k = 0; k < 3; k++)
                        down[k] += s->xyz[i + C][k] - s->xyz[i][k];
                if (c + 1 < C && s->valid[i] && s->valid[i + 1])
                    for (k = 0; k < 3; k++)
                        left[k] += s->xyz[i + 1][k] - s->xyz[i][k];
            }
        for (k = 0; k < 3; k++)
            v->U[k] = -down[k];
        if (norm3(v->U) <= 0 || norm3(left) <= 0)
            return -1;
        cross3(v->B, left, v->U);
        if (norm3(v->B) <= 0)
            return -1;
    }
    cross3(v->R, v->U, v->B);
    return 0;
}

/* Turns view v by yaw (towards the subject's left) and pitch (up), degrees. */
static void turn_view(view *v, double yaw, double pitch)
{
    double a = yaw * PI / 180, b = pitch * PI / 180, B[3], U[3];
    int k;
    for (k = 0; k < 3; k++)
        B[k] = cos(b) * (cos(a) * v->B[k] + sin(a) * v->R[k]) + sin(b) * v->U[k];
    norm3(B);
    for (k = 0; k < 3; k++)
        U[k] = v->U[k] - dot3(v->U, B) * B[k];
    norm3(U);
    memcpy(v->B, B, sizeof B);
    memcpy(v->U, U, sizeof U);
    cross3(v->R, v->U, v->B);
}

/* Centres v on the valid samples and sizes it so they fill 90 % of the picture. */
static int frame_all(view *v, const fsp_scan *s)
{
    double lo[3] = { HUGE_VAL, HUGE_VAL, HUGE_VAL }, hi[3] = { -HUGE_VAL, -HUGE_VAL, -HUGE_VAL };
    int i, k;
    for (i = 0; i < s->rows * s->cols; i++) {
        double p[3], q[3];
        if (!s->valid[i])
            continue;
        for (k = 0; k < 3; k++)
            p[k] = s->xyz[i][k];
        q[0] = dot3(p, v->R);
        q[1] = dot3(p, v->U);
        q[2] = dot3(p, v->B);
        for (k = 0; k < 3; k++) {
            lo[k] = q[k] < lo[k] ? q[k] : lo[k];
            hi[k] = q[k] > hi[k] ? q[k] : hi[k];
        }
    }
    if (!(hi[0] > lo[0]) || !(hi[1] > lo[1]))
        return -1;
    v->radius = 0.5 * (hi[0] - lo[0] > hi[1] - lo[1] ? hi[0] - lo[0] : hi[1] - lo[1]) / 0.9;
    if (0.5 * (hi[2] - lo[2]) > 2.5 * v->radius) /* the depth must fit 1..7 radii */
        v->radius = 0.5 * (hi[2] - lo[2]) / 2.5;
    for (k = 0; k < 3; k++)
        v->target[k] = 0.5 * (lo[0] + hi[0]) * v->R[k] + 0.5 * (lo[1] + hi[1]) * v->U[k] +
                       0.5 * (lo[2] + hi[2]) * v->B[k];
    return isfinite(v->radius) && v->radius > 0 ? 0 : -1;
}

/* Draws the scan seen by v: the grey picture into grey, and where they are not NULL the
 * colour picture into rgb and the depths into z; rgba is the read-back's scratch. 0, or -1
 * with why. */
static int draw_to(unsigned char *grey, unsigned char *rgb, float *rgba, float *z, const fsp_scan *s,
                   const view *v, int color, char *why, size_t whylen)
{
    fsp_renderer *r = renderer_get(why, whylen);
    fsp_scene sc;
    fsp_image img;
    fsp_diag diag = { 0, 0, -1, "", "" };
    fsp_result res;
    int i, k;
    if (!r)
        return -1;
    memset(&sc, 0, sizeof sc);
    sc.scan = s;
    sc.scan_only = 1;
    sc.scan_color = color;
    sc.no_depth = !z;
    sc.lambert = 1;
    sc.skin[0] = sc.skin[1] = sc.skin[2] = 0.8f;
    for (k = 0; k < 3; k++) {
        sc.camera.target[k] = v->target[k];
        sc.camera.x[k] = v->R[k];
        sc.camera.y[k] = v->U[k];
        sc.camera.z[k] = v->B[k];
    }
    for (k = 0; k < 3; k++)
        sc.light[k] = (fsp_real)v->light[k];
    sc.camera.radius = v->radius;
    sc.camera.ortho = 1;
    res = fsp_renderer_draw(r, &sc, NULL, &diag);
    if (res == FSP_OK) {
        img.width = img.height = VIEW_SIZE;
        img.kind = FSP_PIXEL_F32;
        img.rgba = rgba;
        img.z = z;
        res = fsp_renderer_read(r, &img, NULL);
    }
    if (res != FSP_OK) {
        snprintf(why, whylen, "drawing the view: %s: %s (%s)", diag.field, diag.message, fsp_result_string(res));
        return -1;
    }
    for (i = 0; i < VIEW_SIZE * VIEW_SIZE; i++) {
        unsigned char b[3];
        double g = 0;
        for (k = 0; k < 3; k++) {
            double c = rgba[4 * i + k];
            c = c > 0 ? (c < 1 ? c : 1) : 0;
            b[k] = (unsigned char)(255 * c + 0.5);
        }
        if (rgb)
            memcpy(rgb + 3 * i, b, sizeof b);
        g = 0.299 * b[0] + 0.587 * b[1] + 0.114 * b[2];
        grey[i] = (unsigned char)(g + 0.5);
    }
    return 0;
}

/* Draws the scan seen by v into sh (grey, colour and depth). 0, or -1 with why. */
static int draw(shot *sh, const fsp_scan *s, const view *v, int color, char *why, size_t whylen)
{
    return draw_to(sh->grey, sh->rgb, sh->rgba, sh->z, s, v, color, why, whylen);
}

/* The views' renderer made ready beside other work, in two parts, neither of which
 * changes a picture:
 *  - warmer (a thread started by tool_detect_warm): the renderer created and a small grid
 *    drawn and read the way the views are, with the colour or without (the context, the
 *    shaders and their compiled variants, an eighth of a second of CPU); then released to
 *    the thread that draws the views;
 *  - warm_draw in that thread, while it would wait for the model anyway: a grid of the
 *    size of the grid about to be detected on, drawn once. A thread's first draw of a
 *    large grid costs 0.2 s of CPU (256 x 256; a later one 15 ms: llvmpipe's buffers
 *    taken fresh from the heap of the thread that draws), whichever thread drew before.
 * A failure here is met again, and reported, by the views. */
static int g_warm_color;

static void warm_draw(int rows, int cols, int color, shot *sh)
{
    char why[300];
    fsp_scan *s = tool_scan_new(rows, cols);
    view v;
    int r, c, k;
    if (s && sh) {
        memset(&v, 0, sizeof v);
        v.U[1] = v.B[2] = v.R[0] = 1;
        s->has_color = color;
        for (r = 0; r < rows; r++)
            for (c = 0; c < cols; c++) {
                int i = r * cols + c;
                s->valid[i] = 1;
                s->xyz[i][0] = c;
                s->xyz[i][1] = -r;
                s->xyz[i][2] = 0.1 * ((r + c) % 2);
                for (k = 0; k < 3; k++)
                    s->rgb[i][k] = 0.5f;
            }
        if (frame_all(&v, s) == 0)
            (void)draw(sh, s, &v, color, why, sizeof why);
    }
    free(s);
}

/* The views' pictures: the drawing thread's, and the warmer's before it (the drawing
 * thread joins the warmer before its first draw), whose draw maps its 6 MB of pages on
 * the warmer's core instead of the drawing thread's. */
static shot g_shot;

static void *warmer(void *unused)
{
    (void)unused;
    tool_time_mark("render: warm-up starts");
    warm_draw(8, 8, g_warm_color, &g_shot);
    if (g_renderer)
        fsp_renderer_release(g_renderer);
    tool_time_mark("render: warmed");
    return NULL;
}

/* The samples seen by a view: image position (x, y in pixels) and depth from the eye; and
 * the grid's cells binned by the pixels they cover (BIN x BIN pixels a bin): cells of
 * bin b are cell[start[b] .. start[b + 1]). */
#define BIN 8
#define NBIN (VIEW_SIZE / BIN)
typedef struct projected {
    float *x, *y, *d;
    int *start, *cell;
    size_t ncap;
} projected;

static double px_of(const view *v, const double p[3], double *x, double *y)
{
    double q[3];
    int k;
    for (k = 0; k < 3; k++)
        q[k] = p[k] - v->target[k];
    *x = (1 + dot3(q, v->R) / v->radius) * 0.5 * VIEW_SIZE;
    *y = (1 - dot3(q, v->U) / v->radius) * 0.5 * VIEW_SIZE;
    return 4 * v->radius - dot3(q, v->B);
}

/* The bins a cell's corners span (clipped to the picture); 0 when it has no valid
 * triangle or lies outside. */
static int cell_bins(const fsp_scan *s, const projected *pr, int i, int b[4])
{
    int C = s->cols, idx[4] = { i, i + 1, i + C, i + C + 1 }, k, n = 0;
    float lx = 1e30f, hx = -1e30f, ly = 1e30f, hy = -1e30f;
    for (k = 0; k < 4; k++) {
        if (!s->valid[idx[k]])
            continue;
        n++;
        lx = pr->x[idx[k]] < lx ? pr->x[idx[k]] : lx;
        hx = pr->x[idx[k]] > hx ? pr->x[idx[k]] : hx;
        ly = pr->y[idx[k]] < ly ? pr->y[idx[k]] : ly;
        hy = pr->y[idx[k]] > hy ? pr->y[idx[k]] : hy;
    }
    if (n < 3 || hx < 0 || hy < 0 || lx >= VIEW_SIZE || ly >= VIEW_SIZE)
        return 0;
    b[0] = lx < 0 ? 0 : (int)(lx / BIN);
    b[1] = hx >= VIEW_SIZE ? NBIN - 1 : (int)(hx / BIN);
    b[2] = ly < 0 ? 0 : (int)(ly / BIN);
    b[3] = hy >= VIEW_SIZE ? NBIN - 1 : (int)(hy / BIN);
    return 1;
}

/* Projects the samples and bins the cells. 0, or -1 out of memory. */
static int project_all(projected *pr, const fsp_scan *s, const view *v)
{
    int i, k, R = s->rows, C = s->cols, pass;
    size_t total = 0;
    for (i = 0; i < R * C; i++) {
        double p[3], x, y;
        if (!s->valid[i])
            continue;
        for (k = 0; k < 3; k++)
            p[k] = s->xyz[i][k];
        pr->d[i] = (float)px_of(v, p, &x, &y);
        pr->x[i] = (float)x;
        pr->y[i] = (float)y;
    }
    memset(pr->start, 0, (NBIN * NBIN + 1) * sizeof *pr->start);
    for (pass = 0; pass < 2; pass++) {
        for (i = 0; i < R * C; i++) {
            int b[4], bx, by;
            if (i / C + 1 >= R || i % C + 1 >= C || !cell_bins(s, pr, i, b))
                continue;
            /* a cell spanning more than a quarter of the picture is a seam or a spike */
            if (b[1] - b[0] > NBIN / 4 || b[3] - b[2] > NBIN / 4)
                continue;
            for (by = b[2]; by <= b[3]; by++)
                for (bx = b[0]; bx <= b[1]; bx++) {
                    if (pass == 0)
                        pr->start[by * NBIN + bx + 1]++;
                    else
                        pr->cell[pr->start[by * NBIN + bx]++] = i;
                }
        }
        if (pass == 0) {
            for (k = 0; k < NBIN * NBIN; k++)
                pr->start[k + 1] += pr->start[k];
            total = (size_t)pr->start[NBIN * NBIN];
            if (total > pr->ncap) {
                int *c = realloc(pr->cell, total * sizeof *c);
                if (!c)
                    return -1;
                pr->cell = c;
                pr->ncap = total;
            }
        }
    }
    /* the fill advanced each start to the next bin's: shift back */
    for (k = NBIN * NBIN; k > 0; k--)
        pr->start[k] = pr->start[k - 1];
    pr->start[0] = 0;
    return 0;
}

/* The depth at pixel position (x, y), bilinear over finite pixels; +inf when none. */
static double depth_at(const shot *sh, double x, double y)
{
    double fx = x - 0.5, fy = y - 0.5, sum = 0, wsum = 0;
    int x0 = (int)floor(fx), y0 = (int)floor(fy), i, j;
    for (j = 0; j < 2; j++)
        for (i = 0; i < 2; i++) {
            int xi = x0 + i, yj = y0 + j;
            double w = (i ? fx - x0 : 1 - (fx - x0)) * (j ? fy - y0 : 1 - (fy - y0));
            float z;
            if (xi < 0 || yj < 0 || xi >= VIEW_SIZE || yj >= VIEW_SIZE)
                continue;
            z = sh->z[yj * VIEW_SIZE + xi];
            if (!isfinite(z) || w <= 0)
                continue;
            sum += w * z;
            wsum += w;
        }
    return wsum > 0 ? sum / wsum : HUGE_VAL;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Where an opening in the surface (an eye modelled as a hole) lets the view see deep
 * inside: walking out from the point in 24 directions, up to `reach` pixels, the first
 * pixel whose depth is more than `deep` in front of the point's, and on from there while
 * the depth keeps coming nearer, is the opening's rim in that direction. A point missing from the view, or whose rim is found in 16 directions
 * or more (the surface closes round it on two thirds of its sides), takes the median depth of its rim. The rim's
 * pixels and depths go to rx, ry, rz (24 each), their count to *nrim. 1 when it did. */
static int fill_hole(const shot *sh, double x, double y, double reach, double deep, double *z, double rx[24],
                     double ry[24], double rz[24], int *nrim)
{
    double d[24];
    int k, n = 0;
    for (k = 0; k < 24; k++) {
        double a = 2 * PI * k / 24, t;
        for (t = 1; t <= reach; t += 1) {
            double xx = x + t * cos(a), yy = y + t * sin(a), zz = depth_at(sh, xx, yy);
            if (isfinite(zz) && (!isfinite(*z) || zz < *z - deep)) {
                /* up the wall a grid draws from the rim down into the opening, to its top */
                double z2;
                while (t + 1 <= reach && isfinite(z2 = depth_at(sh, x + (t + 1) * cos(a), y + (t + 1) * sin(a))) &&
                       z2 < zz) {
                    zz = z2;
                    t += 1;
                }
                rx[n] = x + t * cos(a);
                ry[n] = y + t * sin(a);
                rz[n] = zz;
                d[n++] = zz;
                break;
            }
        }
    }
    *nrim = n;
    if (n < 16)
        return 0;
    qsort(d, (size_t)n, sizeof d[0], cmp_double);
    *z = d[n / 2];
    return 1;
}

/* The grid position (row, col) the view sees at pixel (x, y) at depth z: of the grid's
 * triangles that cover the pixel, the one whose depth there is nearest z; where none
 * covers it, the valid sample nearest the pixel. 0, or -1 when the grid shows nothing. */
static int grid_at(const fsp_scan *s, const projected *pr, double x, double y, double z, double *row, double *col)
{
    int R = s->rows, C = s->cols, r, best = 0, bx = (int)floor(x / BIN), by = (int)floor(y / BIN), j;
    double bestdz = HUGE_VAL, bestd2 = HUGE_VAL;
    if (bx >= 0 && by >= 0 && bx < NBIN && by < NBIN)
        for (j = pr->start[by * NBIN + bx]; j < pr->start[by * NBIN + bx + 1]; j++) {
            int i0 = pr->cell[j], idx[4] = { i0, i0 + 1, i0 + C, i0 + C + 1 };
            int tri[2][3] = { { 0, 2, 1 }, { 1, 2, 3 } }, t;
            for (t = 0; t < 2; t++) {
                int a = idx[tri[t][0]], b = idx[tri[t][1]], e = idx[tri[t][2]];
                double x0, y0, det, l1, l2, l0, dz;
                if (!s->valid[a] || !s->valid[b] || !s->valid[e])
                    continue;
                x0 = pr->x[a];
                y0 = pr->y[a];
                det = (pr->x[b] - x0) * (pr->y[e] - y0) - (pr->x[e] - x0) * (pr->y[b] - y0);
                if (det == 0)
                    continue;
                l1 = ((x - x0) * (pr->y[e] - y0) - (pr->x[e] - x0) * (y - y0)) / det;
                l2 = ((pr->x[b] - x0) * (y - y0) - (x - x0) * (pr->y[b] - y0)) / det;
                l0 = 1 - l1 - l2;
                if (l0 < -1e-9 || l1 < -1e-9 || l2 < -1e-9)
                    continue;
                dz = isfinite(z) ? fabs(l0 * pr->d[a] + l1 * pr->d[b] + l2 * pr->d[e] - z) : 0;
                if (dz < bestdz) {
                    int ra = a / C, ca = a % C, rb = b / C, cb = b % C, re = e / C, ce = e % C;
                    bestdz = dz;
                    *row = l0 * ra + l1 * rb + l2 * re;
                    *col = l0 * ca + l1 * cb + l2 * ce;
                    best = 1;
                }
            }
        }
    if (best)
        return 0;
    for (r = 0; r < R * C; r++) {
        double d2;
        if (!s->valid[r])
            continue;
        d2 = (pr->x[r] - x) * (pr->x[r] - x) + (pr->y[r] - y) * (pr->y[r] - y);
        if (d2 < bestd2) {
            bestd2 = d2;
            *row = r / C;
            *col = r % C;
            best = 1;
        }
    }
    return best ? 0 : -1;
}

/* The grid position under pixel (x, y) from the rim of an opening around it (n pixels
 * rx, ry at depths rz): the least-squares affine map from the rim's pixels to their grid
 * positions, at the centre. 0, or -1 when fewer than 6 rim pixels lie on the grid. */
static int grid_from_rim(const fsp_scan *s, const projected *pr, double x, double y, const double *rx,
                         const double *ry, const double *rz, int nrim, double *row, double *col)
{
    double m[3][3] = { { 0 } }, br[3] = { 0 }, bc[3] = { 0 }, det;
    int k, n = 0, i, j;
    for (k = 0; k < nrim; k++) {
        double r, c, v[3];
        if (grid_at(s, pr, rx[k], ry[k], rz[k], &r, &c) != 0)
            continue;
        v[0] = rx[k] - x;
        v[1] = ry[k] - y;
        v[2] = 1;
        for (i = 0; i < 3; i++) {
            for (j = 0; j < 3; j++)
                m[i][j] += v[i] * v[j];
            br[i] += v[i] * r;
            bc[i] += v[i] * c;
        }
        n++;
    }
    if (n < 6)
        return -1;
    det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
          m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    if (!(fabs(det) > 0))
        return -1;
    /* the constant term by Cramer's rule: the third column replaced */
    *row = (m[0][0] * (m[1][1] * br[2] - br[1] * m[2][1]) - m[0][1] * (m[1][0] * br[2] - br[1] * m[2][0]) +
            br[0] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])) / det;
    *col = (m[0][0] * (m[1][1] * bc[2] - bc[1] * m[2][1]) - m[0][1] * (m[1][0] * bc[2] - bc[1] * m[2][0]) +
            bc[0] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])) / det;
    return isfinite(*row) && isfinite(*col) ? 0 : -1;
}

/* One view's 68 points on the surface. */
typedef struct pass {
    tool_dlib_face face;
    double p[68][5];  /* row, col, x, y, z */
    int filled[68];
} pass;

/* Carries the 2-D points of `ps->face` seen in v (shot sh) to the grid and the surface. */
static int to_surface(pass *ps, const fsp_scan *s, const view *v, const shot *sh, projected *pr)
{
    double box = ps->face.box[2] - ps->face.box[0], px = 2 * v->radius / VIEW_SIZE;
    int k, q;
    if (project_all(pr, s, v) != 0)
        return -1;
    for (k = 0; k < 68; k++) {
        double x = ps->face.pts[k][0] + 0.5, y = ps->face.pts[k][1] + 0.5, z = depth_at(sh, x, y), z0 = z;
        double row = 0, col = 0, pt[3];
        /* dlib's points are whole pixels: the centre of pixel (i, j) is at i + 0.5 */
        double rx[24], ry[24], rz[24];
        int nrim = 0;
        /* an opening reaches 0.3 of the face box from the point (an eye's length); "deep":
         * a tenth of the box, in scan units */
        ps->filled[k] = fill_hole(sh, x, y, 0.3 * box, 0.1 * box * px, &z, rx, ry, rz, &nrim);
        /* in an opening the grid's rays meet the inside away from where the view sees it:
         * the grid position from the surface round it */
        if (ps->filled[k] && grid_from_rim(s, pr, x, y, rx, ry, rz, nrim, &row, &col) == 0) {
            /* an opening modelled as a hole has no sample there (the scanner's ray passes
             * through it): the point is the rim's surface spanned across it, on the grid */
            if (!(row >= 0 && row <= s->rows - 1 && col >= 0 && col <= s->cols - 1))
                return -1;
            for (q = 0; q < 3; q++)
                pt[q] = v->target[q] + (4 * v->radius - z) * v->B[q] + (x / VIEW_SIZE * 2 - 1) * v->radius * v->R[q] +
                        (1 - y / VIEW_SIZE * 2) * v->radius * v->U[q];
            goto store;
        }
        if (!isfinite(z)) {
            /* off the surface (a jaw point on the silhouette): the nearest sample */
            if (grid_at(s, pr, x, y, HUGE_VAL, &row, &col) != 0)
                return -1;
            if (!fsp_scan_point(s, row, col, pt))
                return -1;
        } else {
            /* the grid position of what the view saw there (the floor of an opening) */
            if (grid_at(s, pr, x, y, isfinite(z0) ? z0 : z, &row, &col) != 0)
                return -1;
            if (ps->filled[k] || !fsp_scan_point(s, row, col, pt)) {
                for (q = 0; q < 3; q++)
                    pt[q] = v->target[q] + (4 * v->radius - z) * v->B[q] +
                            (x / VIEW_SIZE * 2 - 1) * v->radius * v->R[q] +
                            (1 - y / VIEW_SIZE * 2) * v->radius * v->U[q];
            }
        }
    store:
        ps->p[k][0] = row;
        ps->p[k][1] = col;
        for (q = 0; q < 3; q++)
            ps->p[k][2 + q] = pt[q];
    }
    return 0;
}

/* The mirror plane of the 68 points (pairs of the iBUG markup that mirror each other):
 * its normal x (from the subject's right to the left) and the view turned so that it
 * looks along the plane. */
static const int mirror_pairs[][2] = {
    { 0, 16 }, { 1, 15 }, { 2, 14 }, { 3, 13 }, { 4, 12 }, { 5, 11 }, { 6, 10 }, { 7, 9 },
    { 17, 26 }, { 18, 25 }, { 19, 24 }, { 20, 23 }, { 21, 22 }, { 31, 35 }, { 32, 34 },
    { 36, 45 }, { 37, 44 }, { 38, 43 }, { 39, 42 }, { 40, 47 }, { 41, 46 }, { 48, 54 },
    { 49, 53 }, { 50, 52 }, { 60, 64 }, { 61, 63 }, { 67, 65 }, { 59, 55 }, { 58, 56 }
};
#define NPAIRS ((int)(sizeof mirror_pairs / sizeof mirror_pairs[0]))
/* A pair whose direction is further than this from the pairs' median is left out of the
 * mean: a point the depth buffer carried into an opening (the inner lips of a closed
 * mouth seen between them) makes its pair's direction tens of degrees wrong, where the
 * others agree within a few, and one such pair turned a bust's frame 5 degrees. */
#define MIRROR_OUTLIER_DEG 15.0

static void frame_points(view *v, const pass *ps);

/* The normal of the points' mirror plane in x (unit): the mean direction of the pairs
 * within MIRROR_OUTLIER_DEG of their component-wise median. -1 when there is none. */
static int mirror_normal(double x[3], const pass *ps)
{
    double n[NPAIRS][3], med[3], col[NPAIRS];
    int i, k, m = 0;
    for (i = 8; i < NPAIRS; i++) { /* the jaw's silhouette points are the least sure */
        for (k = 0; k < 3; k++)
            n[m][k] = ps->p[mirror_pairs[i][1]][2 + k] - ps->p[mirror_pairs[i][0]][2 + k];
        if (norm3(n[m]) > 0)
            m++;
    }
    if (m == 0)
        return -1;
    for (k = 0; k < 3; k++) {
        for (i = 0; i < m; i++)
            col[i] = n[i][k];
        qsort(col, (size_t)m, sizeof col[0], cmp_double);
        med[k] = m % 2 ? col[m / 2] : 0.5 * (col[m / 2 - 1] + col[m / 2]);
    }
    if (norm3(med) <= 0)
        return -1;
    x[0] = x[1] = x[2] = 0;
    for (i = 0; i < m; i++)
        if (dot3(n[i], med) >= cos(MIRROR_OUTLIER_DEG * PI / 180))
            for (k = 0; k < 3; k++)
                x[k] += n[i][k];
    if (norm3(x) <= 0)
        memcpy(x, med, sizeof med);
    return 0;
}

static int mirror_view(view *out, const view *v, const pass *ps)
{
    double x[3], B[3];
    int k;
    if (mirror_normal(x, ps) != 0)
        return -1;
    *out = *v;
    for (k = 0; k < 3; k++)
        B[k] = v->B[k] - dot3(v->B, x) * x[k];
    if (norm3(B) <= 0)
        return -1;
    memcpy(out->B, B, sizeof B);
    memcpy(out->R, x, sizeof x);
    cross3(out->U, out->B, out->R);
    norm3(out->U);
    return 0;
}

/* How far three lines up the face lean towards the viewer on an upright head, in the
 * points' mirror plane, degrees: mouth centre (48-67) to eye centre (36-47), nose base (33)
 * to bridge (27), chin (8) to bridge. The means over dlib's points on ICT-FaceKit random
 * identities train00-09, upright in their mesh's axes (docs/landmarks.md: held out on
 * train10-17 and the six shared ICT heads). */
#define LEAN_MOUTH_EYES (-11.5)
#define LEAN_NOSE (-13.4)
#define LEAN_CHIN 3.9
/* A face pitched less than this from the view is left as it is (the estimate's scatter
 * on upright heads is about a degree). */
#define PITCH_MIN 4.0

static double lean(const double d[3], const view *v)
{
    return atan2(dot3(d, v->B), dot3(d, v->U)) * 180 / PI;
}

/* The face's pitch in view v (degrees; positive: its top leans towards the viewer, the
 * face looks down): the mean of the three lines' leans beyond an upright head's. */
static double face_pitch(const pass *ps, const view *v)
{
    double eye[3] = { 0, 0, 0 }, mouth[3] = { 0, 0, 0 }, a[3], b[3], c[3];
    int k, q;
    for (k = 36; k < 48; k++)
        for (q = 0; q < 3; q++)
            eye[q] += ps->p[k][2 + q] / 12;
    for (k = 48; k < 68; k++)
        for (q = 0; q < 3; q++)
            mouth[q] += ps->p[k][2 + q] / 20;
    for (q = 0; q < 3; q++) {
        a[q] = eye[q] - mouth[q];
        b[q] = ps->p[27][2 + q] - ps->p[33][2 + q];
        c[q] = ps->p[27][2 + q] - ps->p[8][2 + q];
    }
    return ((lean(a, v) - LEAN_MOUTH_EYES) + (lean(b, v) - LEAN_NOSE) + (lean(c, v) - LEAN_CHIN)) / 3;
}

/* The view of the face from its front: v turned to look along the points' mirror plane
 * (mirror_view), then tilted by the face's pitch where it is PITCH_MIN or more, framed on
 * the points. */
static void face_view(view *out, const view *v, const pass *ps)
{
    double t, U[3], B[3];
    int k;
    if (mirror_view(out, v, ps) != 0)
        *out = *v;
    t = face_pitch(ps, out);
    if (fabs(t) >= PITCH_MIN && fabs(t) <= 45) {
        double ct = cos(t * PI / 180), st = sin(t * PI / 180);
        for (k = 0; k < 3; k++) {
            U[k] = ct * out->U[k] + st * out->B[k];
            B[k] = ct * out->B[k] - st * out->U[k];
        }
        memcpy(out->U, U, sizeof U);
        memcpy(out->B, B, sizeof B);
    }
    frame_points(out, ps);
}

/* Frames v on the 68 points: their extent fills 60 % of the picture (the head about 90 %). */
static void frame_points(view *v, const pass *ps)
{
    double lo[2] = { HUGE_VAL, HUGE_VAL }, hi[2] = { -HUGE_VAL, -HUGE_VAL }, c[3] = { 0, 0, 0 }, ext;
    int k, q;
    for (k = 0; k < 68; k++) {
        double p[3] = { ps->p[k][2], ps->p[k][3], ps->p[k][4] }, a = dot3(p, v->R), b = dot3(p, v->U);
        lo[0] = a < lo[0] ? a : lo[0];
        hi[0] = a > hi[0] ? a : hi[0];
        lo[1] = b < lo[1] ? b : lo[1];
        hi[1] = b > hi[1] ? b : hi[1];
        for (q = 0; q < 3; q++)
            c[q] += p[q] / 68;
    }
    ext = hi[0] - lo[0] > hi[1] - lo[1] ? hi[0] - lo[0] : hi[1] - lo[1];
    v->radius = 0.5 * ext / 0.6;
    {
        double cb = dot3(c, v->B);
        for (q = 0; q < 3; q++)
            v->target[q] = 0.5 * (lo[0] + hi[0]) * v->R[q] + 0.5 * (lo[1] + hi[1]) * v->U[q] + cb * v->B[q];
    }
}

static void companions_begin(const fsp_scan *s, const view *v, const unsigned char *grey, int color, int serial);
static void companions_drop(void);

/* One view: draw, find the face, carry it to the surface. 1 found, 0 none, -1 error. With
 * `final` (the final view), its other searches for the median start as soon as it is
 * drawn, and its companion is drawn, beside its own search (companions_begin;
 * median_of_views takes them, companions_drop drops them). */
static int look(pass *ps, const fsp_scan *s, const view *v, int color, shot *sh, projected *pr,
                const tool_detect_opts *final, char *why, size_t whylen)
{
    tool_dlib *d = dlib_get();
    int f;
    if (!d) {
        snprintf(why, whylen, "%s", g_dlib_err);
        return -1;
    }
    if (draw(sh, s, v, color, why, whylen) != 0)
        return -1;
    tool_time_mark("detect: view drawn");
    if (final)
        companions_begin(s, v, sh->grey, color, final->serial);
    f = tool_dlib_find(d, sh->grey, VIEW_SIZE, VIEW_SIZE, &ps->face, why, whylen);
    tool_time_mark("detect: dlib found");
    if (f <= 0)
        return f;
    if (to_surface(ps, s, v, sh, pr) != 0) {
        snprintf(why, whylen, "the face found in the view lies off the grid");
        return -1;
    }
    return 1;
}

/* The final view's points are the per-point median over pictures of that view, each
 * searched by dlib as it is and left-right mirrored (tool_dlib_find_mirrored): the view
 * itself, lit from the renderer's 40 degrees above the view direction at its own size, and
 * one companion of the same direction and centre lit from LIGHT_UP_2 degrees with the face
 * COMPANION_SMALLER times smaller. dlib's points on one picture move by a few pixels with
 * the shading and the pixel grid, and lean to one side in the mirror the way they lean to
 * the other in the picture (its cascade is not left-right symmetric); the median over
 * pictures and their mirrors is steadier, and a mirror costs a search, not a drawing.
 * The set was chosen on ICT-FaceKit random identities train00-09 and the six shared ICT
 * heads (docs/landmarks.md: held out on train10-19 and Fran); the light and the size were
 * chosen there before the mirrors. */
#define LIGHT_UP_2 25.0
#define COMPANION_SMALLER 1.25
#define NCOMPANION TOOL_DLIB_VIEWS

/* The pictures of the final view in the median, the view first (drawn and searched as it
 * is already), each with the searches it gets; TOOL_DLIB_PICTURES of them, TOOL_DLIB_VIEWS
 * searches in all. */
typedef struct picture_in_median {
    double light_up, smaller; /* degrees above the view direction; the face this much smaller */
    int plain, mirrored;      /* searched as drawn, searched mirrored */
} picture_in_median;

static const picture_in_median in_median[TOOL_DLIB_PICTURES] = {
    { 40, 1, 0, 1 }, /* the view: its own search is the median's first */
    { LIGHT_UP_2, COMPANION_SMALLER, 1, 1 },
};

/* The searches in_median names beside the view's own. */
#define NSEARCH (TOOL_DLIB_VIEWS - 1)

/* The view v with companion light `up` (degrees above the view direction) and the face
 * `times` times smaller in the picture. */
static void companion_view(view *w, const view *v, double up, double times)
{
    double a = up * PI / 180;
    *w = *v;
    w->radius = v->radius * times;
    w->light[0] = 0;
    w->light[1] = sin(a);
    w->light[2] = cos(a);
}

/* The final view's other searches (in_median's, but the view's own) and the companion
 * pictures they search. The view's picture is there as soon as it is drawn; the drawing
 * thread then draws the companions, with the views' renderer (it stays on that thread,
 * which has drawn at this size before: see warm_draw), the grey picture alone. A second
 * thread with a face detector of its own (dlib's is not shared between threads; the shape
 * model is) takes the searches as their pictures are there, beside the drawing thread's
 * drawing and its search of the view; the drawing thread, done with those, takes what is
 * left. Each search's answer goes to its own slot, in in_median's order, so the median
 * sees the same faces in the same order whichever thread made which search. On one core,
 * without the second thread (its start or its detector failed) or when asked for
 * (`serial`), the drawing thread makes them all, with the same answers. */
typedef struct companions {
    view w[TOOL_DLIB_PICTURES];            /* picture i's view (0: the view itself) */
    unsigned char grey[TOOL_DLIB_PICTURES][VIEW_SIZE * VIEW_SIZE]; /* the companions' (from 1) */
    const unsigned char *pic[TOOL_DLIB_PICTURES]; /* picture i: 0 the view's own (the shot's,
                                            * not written while started), then grey[i] */
    int drawn[TOOL_DLIB_PICTURES];         /* 1 drawn; 0 not (draw_why[i] says why) */
    char draw_why[TOOL_DLIB_PICTURES][300];
    int nsearch;                           /* the searches, in the median's order: */
    int picture[NSEARCH], mirrored[NSEARCH]; /* which picture, searched mirrored or not */
    tool_dlib_face face[NSEARCH];
    int found[NSEARCH];                    /* tool_dlib_find's answer: 1, 0, -1 (why[j]) */
    char why[NSEARCH][300];
    /* under lock: searches [0, ready) have their pictures; [0, next) taken by a searcher;
     * closed: no more pictures will be drawn */
    pthread_mutex_t lock;
    pthread_cond_t more;
    int ready, next, closed;
    view v;                                /* the view they are companions of */
    int started, threaded;                 /* companions_start ran; with the thread side */
    pthread_t side;
} companions;

static companions g_companions;
/* The second thread's face detector, opened by it the first time (kept for the process,
 * as g_dlib is: `au learn` detects on many grids). */
static tool_dlib *g_dlib_side;

/* The next search whose picture is there and which no searcher took, waiting for one while
 * more pictures may come (wait) or not; -1 when none is left. */
static int companion_take(companions *cs, int wait)
{
    int j = -1;
    pthread_mutex_lock(&cs->lock);
    while (wait && cs->next >= cs->ready && !cs->closed)
        pthread_cond_wait(&cs->more, &cs->lock);
    if (cs->next < cs->ready)
        j = cs->next++;
    pthread_mutex_unlock(&cs->lock);
    return j;
}

static void companion_search(companions *cs, tool_dlib *d, int j)
{
    const unsigned char *grey = cs->pic[cs->picture[j]];
    if (cs->mirrored[j])
        cs->found[j] = tool_dlib_find_mirrored(d, grey, VIEW_SIZE, VIEW_SIZE, &cs->face[j], cs->why[j],
                                               sizeof cs->why[j]);
    else
        cs->found[j] = tool_dlib_find(d, grey, VIEW_SIZE, VIEW_SIZE, &cs->face[j], cs->why[j], sizeof cs->why[j]);
    tool_time_mark(cs->mirrored[j] ? "detect: mirror found" : "detect: companion found");
}

static void *companion_searcher(void *arg)
{
    companions *cs = arg;
    char err[600];
    int j;
    if (!g_dlib_side && !(g_dlib_side = tool_dlib_open(NULL, err, sizeof err)))
        return NULL; /* the drawing thread makes them all */
    while ((j = companion_take(cs, 1)) >= 0)
        companion_search(cs, g_dlib_side, j);
    return NULL;
}

/* The searches [0, n) whose pictures are 0 .. i. */
static int searches_up_to(const companions *cs, int i)
{
    int j = 0;
    while (j < cs->nsearch && cs->picture[j] <= i)
        j++;
    return j;
}

/* Starts the searches of v, whose picture `grey` is drawn (the view's shot: not written
 * again until companions_end): the second thread started unless serial and handed the
 * view's own searches, then every companion drawn (in_median's from 1) and handed to it as
 * it is drawn. Without the thread the searches are made by companions_end. A picture that
 * could not be drawn ends the drawing (its draw_why says why; those after it stay
 * undrawn). */
static void companions_start(companions *cs, const fsp_scan *s, const view *v, const unsigned char *grey, int color,
                             int serial)
{
    int i, j;
    cs->v = *v;
    cs->started = 1;
    cs->threaded = 0;
    cs->nsearch = 0;
    for (i = 0; i < TOOL_DLIB_PICTURES; i++) {
        const picture_in_median *c = &in_median[i];
        cs->drawn[i] = i == 0;
        cs->pic[i] = i == 0 ? grey : cs->grey[i];
        snprintf(cs->draw_why[i], sizeof cs->draw_why[i], "a picture of the final view was not drawn");
        companion_view(&cs->w[i], v, c->light_up, c->smaller);
        if (c->plain && cs->nsearch < NSEARCH) {
            cs->picture[cs->nsearch] = i;
            cs->mirrored[cs->nsearch++] = 0;
        }
        if (c->mirrored && cs->nsearch < NSEARCH) {
            cs->picture[cs->nsearch] = i;
            cs->mirrored[cs->nsearch++] = 1;
        }
    }
    for (j = 0; j < cs->nsearch; j++) {
        cs->found[j] = -1;
        snprintf(cs->why[j], sizeof cs->why[j], "a picture of the final view was not searched");
    }
    cs->next = 0;
    cs->ready = searches_up_to(cs, 0);
    cs->closed = TOOL_DLIB_PICTURES < 2;
    if (!serial && pthread_mutex_init(&cs->lock, NULL) == 0) {
        if (pthread_cond_init(&cs->more, NULL) == 0) {
            if (pthread_create(&cs->side, NULL, companion_searcher, cs) == 0)
                cs->threaded = 1;
            else
                pthread_cond_destroy(&cs->more);
        }
        if (!cs->threaded)
            pthread_mutex_destroy(&cs->lock);
    }
    for (i = 1; i < TOOL_DLIB_PICTURES; i++) {
        /* the read-back's scratch: the views' own (their pictures are converted; its pages
         * are mapped already, where fresh ones cost a page fault each) */
        int ok = draw_to(cs->grey[i], NULL, g_shot.rgba, NULL, s, &cs->w[i], color, cs->draw_why[i],
                         sizeof cs->draw_why[i]) == 0;
        tool_time_mark("detect: companion drawn");
        cs->drawn[i] = ok;
        if (cs->threaded) {
            pthread_mutex_lock(&cs->lock);
            if (ok)
                cs->ready = searches_up_to(cs, i);
            cs->closed = !ok || i + 1 == TOOL_DLIB_PICTURES;
            pthread_cond_signal(&cs->more);
            pthread_mutex_unlock(&cs->lock);
        }
        if (!ok)
            break;
    }
}

/* Ends what companions_start began: the searches no thread took made here with d, the
 * drawing thread's detector, and the second thread joined; on return every search of a
 * drawn picture has its found, face and why set. d NULL: the searches are not wanted (the
 * view showed no sure face): no more are made, the thread is joined. Nothing when none
 * started. */
static void companions_end(companions *cs, tool_dlib *d)
{
    int j;
    if (!cs->started)
        return;
    cs->started = 0;
    if (!cs->threaded) {
        for (j = 0; d && j < cs->nsearch && cs->drawn[cs->picture[j]]; j++)
            companion_search(cs, d, j);
        return;
    }
    if (!d) {
        pthread_mutex_lock(&cs->lock);
        cs->next = cs->ready;
        cs->closed = 1;
        pthread_mutex_unlock(&cs->lock);
    }
    /* FSP_TEST_SIDE_SEARCHES, a test's hook (tests/test_detect.c): the drawing thread
     * takes none, so every search is the second thread's and a missing join shows */
    while (d && !getenv("FSP_TEST_SIDE_SEARCHES") && (j = companion_take(cs, 0)) >= 0)
        companion_search(cs, d, j);
    pthread_join(cs->side, NULL);
    pthread_cond_destroy(&cs->more);
    pthread_mutex_destroy(&cs->lock);
}

static void companions_begin(const fsp_scan *s, const view *v, const unsigned char *grey, int color, int serial)
{
    companions_end(&g_companions, NULL);
    companions_start(&g_companions, s, v, grey, color, serial);
}

static void companions_drop(void)
{
    companions_end(&g_companions, NULL);
}

/* The median of x[0..n), n <= NCOMPANION, in place (sorted). */
static double median_in_place(double *x, int n)
{
    qsort(x, (size_t)n, sizeof x[0], cmp_double);
    return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

/* A search's answer (found: tool_dlib_find's, 1 or 0) in a picture of the final view (ps:
 * found in the view) with the face `smaller` times smaller: a sure face whose box's centre,
 * mapped to the view's picture, lies in the view's own box gets its points, mapped there,
 * into pts[*n] and *n counted. */
static void add_search(double pts[NCOMPANION][68][2], int *n, const tool_dlib_face *face, int found, double smaller,
                       const pass *ps)
{
    double cx, cy;
    int k, q;
    if (found <= 0 || face->score < TOOL_DLIB_MIN_SCORE || *n >= NCOMPANION)
        return;
    /* the same face: its box's centre, in v's picture, inside the view's own box */
    cx = 0.5 * VIEW_SIZE + (0.5 * (face->box[0] + face->box[2]) - 0.5 * VIEW_SIZE) * smaller;
    cy = 0.5 * VIEW_SIZE + (0.5 * (face->box[1] + face->box[3]) - 0.5 * VIEW_SIZE) * smaller;
    if (!(cx > ps->face.box[0] && cx < ps->face.box[2] && cy > ps->face.box[1] && cy < ps->face.box[3]))
        return;
    /* pixel centres at i + 0.5 in both pictures */
    for (k = 0; k < 68; k++)
        for (q = 0; q < 2; q++)
            pts[*n][k][q] = 0.5 * VIEW_SIZE + (face->pts[k][q] + 0.5 - 0.5 * VIEW_SIZE) * smaller - 0.5;
    (*n)++;
}

/* Takes v's searches that in_median names beside its own (started with the view's search
 * by companions_begin, or here: the companion drawn, the searches made on either thread,
 * their answers in in_median's order), takes each of the 68 points' median in v's picture
 * over the searches where dlib found a sure face (ps, found in v and drawn in sh, among
 * them), and carries the median to the surface in sh. The pictures share direction and
 * centre, so a companion's pixel maps to v's by the ratio of their half sides about the
 * picture's centre; the median is taken there, in the picture, before depth: each point is
 * then carried once by to_surface's rules (openings, the silhouette), and stays on the
 * surface, where a component-wise median of 3-D points on a curved face need not.
 * spread[k] gets the rms distance of the searches' point k from the median, in scan units.
 * Returns the number of searches in the median (1: ps as it was, spread 0), -1 on an error
 * (why). *drawn counts the companions drawn. */
static int median_of_views(pass *ps, const fsp_scan *s, const view *v, const shot *sh, projected *pr, int color,
                           int serial, double spread[68], double views[NCOMPANION][68][2], int *drawn, char *why,
                           size_t whylen)
{
    double pts[NCOMPANION][68][2], col[NCOMPANION], px = 2 * v->radius / VIEW_SIZE;
    tool_dlib *d = dlib_get();
    companions *cs = &g_companions;
    pass keep = *ps;
    int n = 1, i, j, k, q;
    for (k = 0; k < 68; k++) {
        spread[k] = 0;
        for (q = 0; q < 2; q++)
            pts[0][k][q] = ps->face.pts[k][q];
    }
    if (!d)
        return 1;
    if (!cs->started || memcmp(&cs->v, v, sizeof *v) != 0) { /* not started with the view's search */
        companions_end(cs, NULL);
        companions_start(cs, s, v, sh->grey, color, serial);
    }
    companions_end(cs, d);
    for (i = 1; i < TOOL_DLIB_PICTURES; i++)
        *drawn += cs->drawn[i];
    for (j = 0; j < cs->nsearch; j++) {
        int at = cs->picture[j];
        if (!cs->drawn[at]) {
            snprintf(why, whylen, "%s", cs->draw_why[at]);
            return -1;
        }
        if (cs->found[j] < 0) {
            snprintf(why, whylen, "%s", cs->why[j]);
            return -1;
        }
        add_search(pts, &n, &cs->face[j], cs->found[j], in_median[at].smaller, ps);
    }
    memcpy(views, pts, (size_t)n * sizeof pts[0]);
    if (n == 1)
        return 1;
    for (k = 0; k < 68; k++) {
        double m[2], ss = 0;
        for (q = 0; q < 2; q++) {
            for (i = 0; i < n; i++)
                col[i] = pts[i][k][q];
            m[q] = median_in_place(col, n);
            ps->face.pts[k][q] = m[q];
        }
        for (i = 0; i < n; i++)
            ss += (pts[i][k][0] - m[0]) * (pts[i][k][0] - m[0]) + (pts[i][k][1] - m[1]) * (pts[i][k][1] - m[1]);
        spread[k] = sqrt(ss / n) * px;
    }
    if (to_surface(ps, s, v, sh, pr) != 0) { /* a median off the grid: the view's own points */
        *ps = keep;
        memcpy(views, pts, sizeof pts[0]);
        for (k = 0; k < 68; k++)
            spread[k] = 0;
        return 1;
    }
    return n;
}

/* The five points refined on the surface near where the 68 points put them
 * (fsp_landmarks_refine), for the features `which` names (TOOL_REFINE_*): a refined point
 * replaces dlib's only where the refinement found one (confidence above 0); dlib's
 * confidence stands. A refinement that fails leaves the points as they were. */
static void refine_five(fsp_landmarks_found *found, const fsp_scan *scan, int which, int no_color)
{
    static const int bit[5] = { TOOL_REFINE_EYES, TOOL_REFINE_EYES, TOOL_REFINE_MOUTH, TOOL_REFINE_MOUTH,
                                TOOL_REFINE_NOSE };
    fsp_landmarks_seed seed;
    fsp_landmarks_detect_desc desc;
    fsp_landmarks_found got;
    fsp_diag diag = { 0, 0, -1, "", "" };
    size_t size = fsp_landmarks_detect_work_size(scan->rows, scan->cols);
    void *work;
    int k, q;
    if (!(which & (TOOL_REFINE_EYES | TOOL_REFINE_MOUTH | TOOL_REFINE_NOSE)) || !(work = malloc(size)))
        return;
    memset(&seed, 0, sizeof seed);
    memset(&desc, 0, sizeof desc);
    desc.no_color = no_color;
    for (k = 0; k < FSP_FEATURE_COUNT; k++) {
        seed.row[k] = found->lm.row[k];
        seed.col[k] = found->lm.col[k];
    }
    seed.row[FSP_FEATURE_COUNT] = found->nose_row;
    seed.col[FSP_FEATURE_COUNT] = found->nose_col;
    if (fsp_landmarks_refine(&got, scan, &seed, &desc, work, size, &diag) == FSP_OK)
        for (k = 0; k < 5; k++) {
            if (!(which & bit[k]) || !(got.confidence[k] > 0))
                continue;
            if (k < 4) {
                found->lm.row[k] = got.lm.row[k];
                found->lm.col[k] = got.lm.col[k];
            } else {
                found->nose_row = got.nose_row;
                found->nose_col = got.nose_col;
            }
            for (q = 0; q < 3; q++)
                found->xyz[k][q] = got.xyz[k][q];
        }
    free(work);
}

static void mean_rc(const pass *ps, int a, int b, double *row, double *col)
{
    int k;
    *row = *col = 0;
    for (k = a; k <= b; k++) {
        *row += ps->p[k][0] / (b - a + 1);
        *col += ps->p[k][1] / (b - a + 1);
    }
}

static double clamp01(double x)
{
    return x < 0 ? 0 : x > 1 ? 1 : x;
}

/* Draws the overlay: the last view with the 68 points as small discs (eyes, mouth corners
 * and nose tip red, the others yellow). */
static int write_overlay(const char *path, const shot *sh, const pass *ps)
{
    unsigned char *img = malloc((size_t)VIEW_SIZE * VIEW_SIZE * 4);
    fsp_image im;
    tool_out out;
    fsp_diag diag = { 0, 0, -1, "", "" };
    fsp_result r;
    int i, k;
    if (!img) {
        tool_error("out of memory");
        return -1;
    }
    for (i = 0; i < VIEW_SIZE * VIEW_SIZE; i++) {
        for (k = 0; k < 3; k++)
            img[4 * i + k] = sh->rgb[3 * i + k];
        img[4 * i + 3] = 255;
    }
    for (k = 0; k < 68; k++) {
        int cx = (int)ps->face.pts[k][0], cy = (int)ps->face.pts[k][1], dx, dy;
        int key = k == 30 || k == 48 || k == 54 || (k >= 36 && k <= 47);
        for (dy = -3; dy <= 3; dy++)
            for (dx = -3; dx <= 3; dx++) {
                int x = cx + dx, y = cy + dy;
                unsigned char *p;
                if (dx * dx + dy * dy > 9 || x < 0 || y < 0 || x >= VIEW_SIZE || y >= VIEW_SIZE)
                    continue;
                p = img + 4 * ((size_t)y * VIEW_SIZE + (size_t)x);
                if (dx * dx + dy * dy > 4) {
                    p[0] = p[1] = p[2] = 0;
                } else {
                    p[0] = 255;
                    p[1] = key ? 30 : 220;
                    p[2] = key ? 30 : 0;
                }
            }
    }
    im.width = im.height = VIEW_SIZE;
    im.kind = FSP_PIXEL_U8;
    im.rgba = img;
    im.z = NULL;
    if (tool_out_open(&out, path) != 0) {
        free(img);
        return -1;
    }
    r = fsp_png_encode(&im, NULL, tool_out_sink, &out, &diag);
    free(img);
    if (r != FSP_OK) {
        tool_out_abort(&out);
        tool_report(path, r, &diag);
        return -1;
    }
    return tool_out_commit(&out);
}

/* The dlib pipeline. 0 found, 1 no face (why says what was tried), -1 error. */
static int dlib_points(tool_detection *out, const fsp_scan *s, const tool_detect_opts *o, const tool_detection *guide,
                       const double gc[3], double gk, char *why, size_t whylen)
{
    shot *const sh = &g_shot;
    static const double tries[][2] = { { 0, 0 }, { -30, 0 }, { 30, 0 }, { 0, -15 }, { 0, 15 },
                                       { 180, 0 }, { 90, 0 }, { -90, 0 } };
    projected pr;
    pass *p1 = NULL, *p2 = NULL;
    view front, v1, v2;
    int color = s->has_color && !o->no_color, k, t, f = 0, rc = -1, final = 0;
    /* the final view's companions, for the median (median_of_views) */
    const tool_detect_opts *with = o->quick || o->one_view ? NULL : o;
    double iod, best = -HUGE_VAL, spread[68];
    size_t n = (size_t)s->rows * (size_t)s->cols;
    memset(&pr, 0, sizeof pr);
    pr.x = malloc(n * sizeof *pr.x);
    pr.y = malloc(n * sizeof *pr.y);
    pr.d = malloc(n * sizeof *pr.d);
    pr.start = malloc((NBIN * NBIN + 1) * sizeof *pr.start);
    p1 = calloc(1, sizeof *p1);
    p2 = calloc(1, sizeof *p2);
    if (!pr.x || !pr.y || !pr.d || !pr.start || !p1 || !p2) {
        snprintf(why, whylen, "out of memory");
        goto done;
    }
    if (s->rows < 8 || s->cols < 8 || fsp_scan_count_valid(s) < 16) {
        snprintf(why, whylen, "the grid is too small (%d x %d, %d valid samples: at least 8 x 8 and 16)", s->rows,
                 s->cols, fsp_scan_count_valid(s));
        goto done;
    }
    for (k = 0; k < s->rows * s->cols; k++)
        if (s->valid[k] && !(isfinite(s->xyz[k][0]) && isfinite(s->xyz[k][1]) && isfinite(s->xyz[k][2]))) {
            snprintf(why, whylen, "sample (%d, %d) is not finite", k / s->cols, k % s->cols);
            goto done;
        }
    if (front_view(&front, s) != 0) {
        snprintf(why, whylen, "the grid has no direction to look at it from (too few valid samples)");
        goto done;
    }
    out->views = 0;
    if (guide) {
        /* The guide's points (another grid of this surface, in the scan's units) stand in
         * for the first view: the view they give is drawn, and their agreement with it
         * feeds the confidence. Where it shows no sure face, the views below as without. */
        v1 = front;
        {
            {
                for (k = 0; k < 68; k++) {
                    p1->p[k][0] = p1->p[k][1] = -1;
                    for (t = 0; t < 3; t++)
                        p1->p[k][2 + t] = (guide->p68[k][2 + t] - gc[t]) * gk;
                }
                p1->face.score = guide->score;
                face_view(&v2, &v1, p1);
                out->views++;
                f = look(p2, s, &v2, color, sh, &pr, with, why, whylen);
                if (f < 0)
                    goto done;
                if (f > 0 && p2->face.score >= TOOL_DLIB_MIN_SCORE) {
                    final = 1;
                    goto found;
                }
                companions_drop();
                f = 0;
            }
        }
    }
    /* The grid's front first; where it shows no face, turned and tilted views. */
    for (t = 0; t < (int)(sizeof tries / sizeof tries[0]) && f == 0; t++) {
        v1 = front;
        turn_view(&v1, tries[t][0], tries[t][1]);
        if (frame_all(&v1, s) != 0)
            continue; /* seen edge-on: nothing to draw from there */
        out->views++;
        f = look(p1, s, &v1, color, sh, &pr, NULL, why, whylen);
        if (f < 0)
            goto done;
    }
    if (f == 0) {
        snprintf(why, whylen, "dlib found no face in %d views (front, turned 30 degrees either way, tilted 15 "
                              "degrees up and down, from behind and from either side)", out->views);
        rc = 1;
        goto done;
    }
    /* Again from the direction the points' mirror plane gives, framed on the face. */
    face_view(&v2, &v1, p1);
    if (o->quick) { /* the direction alone: the first view's points stand */
        *p2 = *p1;
        goto found;
    }
    out->views++;
    f = look(p2, s, &v2, color, sh, &pr, with, why, whylen);
    if (f < 0)
        goto done;
    if (f == 0) { /* the first view's points stand */
        companions_drop();
        *p2 = *p1;
        v2 = v1;
        if (draw(sh, s, &v1, color, why, whylen) != 0)
            goto done;
    } else {
        final = 1;
    }
found:
    best = p2->face.score;
    for (k = 0; k < 68; k++)
        spread[k] = 0;
    out->median_of = 1;
    memcpy(out->views68[0], p2->face.pts, sizeof out->views68[0]);
    if (final && !o->quick && !o->one_view &&
        (out->median_of = median_of_views(p2, s, &v2, sh, &pr, color, o->serial, spread, out->views68, &out->views,
                                          why, whylen)) < 0)
        goto done;
    memcpy(out->px68, p2->face.pts, sizeof out->px68);
    out->score = best;
    {
        double eye1[3] = { 0, 0, 0 }, eye2[3] = { 0, 0, 0 }, d[3];
        for (k = 36; k < 42; k++)
            for (t = 0; t < 3; t++) {
                eye1[t] += p2->p[k][2 + t] / 6;
                eye2[t] += p2->p[k + 6][2 + t] / 6;
            }
        for (t = 0; t < 3; t++)
            d[t] = eye2[t] - eye1[t];
        iod = sqrt(dot3(d, d));
    }
    out->has68 = 1;
    for (k = 0; k < 68; k++) {
        double d = 0;
        for (t = 0; t < 3; t++)
            d += (p2->p[k][2 + t] - p1->p[k][2 + t]) * (p2->p[k][2 + t] - p1->p[k][2 + t]);
        d = sqrt(d);
        memcpy(out->p68[k], p2->p[k], sizeof out->p68[k]);
        out->filled68[k] = (unsigned char)p2->filled[k];
        /* dlib's score (0.8 and more: sure) times how well the two directions' views
         * agree and how well the final view's companions agree (each: a fifth of the eye
         * distance apart, none) */
        out->conf68[k] = clamp01(best / 0.8) * clamp01(1 - d / (0.2 * iod)) * clamp01(1 - spread[k] / (0.2 * iod));
    }
    {
        fsp_landmarks_found *fd = &out->found;
        static const int lo[5] = { 36, 42, 48, 54, 30 }, hi[5] = { 41, 47, 48, 54, 30 };
        memset(fd, 0, sizeof *fd);
        for (k = 0; k < 5; k++) {
            double row, col, c = 0;
            int q;
            mean_rc(p2, lo[k], hi[k], &row, &col);
            for (q = lo[k]; q <= hi[k]; q++)
                c += out->conf68[q] / (hi[k] - lo[k] + 1);
            if (k < 4) {
                fd->lm.row[k] = row;
                fd->lm.col[k] = col;
            } else {
                fd->nose_row = row;
                fd->nose_col = col;
            }
            fd->confidence[k] = c;
            if (!fsp_scan_point(s, row, col, fd->xyz[k]))
                for (q = 0; q < 3; q++) {
                    int a;
                    fd->xyz[k][q] = 0;
                    for (a = lo[k]; a <= hi[k]; a++)
                        fd->xyz[k][q] += p2->p[a][2 + q] / (hi[k] - lo[k] + 1);
                }
        }
        refine_five(fd, s, o->refine, color == 0);
        tool_time_mark("detect: refined");
    }
    {
        double b = dot3(v2.B, front.B), r = dot3(v2.B, front.R), u = dot3(v2.B, front.U);
        out->yaw = atan2(r, b) * 180 / PI;
        out->pitch = atan2(u, sqrt(r * r + b * b)) * 180 / PI;
        memcpy(out->view_dir, v2.B, sizeof v2.B);
    }
    out->used = TOOL_DETECTOR_DLIB;
    if (o->overlay && write_overlay(o->overlay, sh, p2) != 0) {
        snprintf(why, whylen, "the overlay was not written");
        goto done;
    }
    rc = 0;
done:
    companions_drop(); /* started for a view whose median was not taken */
    free(pr.x);
    free(pr.y);
    free(pr.d);
    free(pr.start);
    free(pr.cell);
    free(p1);
    free(p2);
    return rc;
}
#endif


#ifdef FSP_HAVE_DLIB
/* The dlib path draws a copy of the grid moved to its centroid and scaled to an rms
 * radius of 1, so the views, the depth buffer and every tolerance of the drawing see the
 * same numbers whatever the scan's unit; (row, col) and the directions do not change and
 * xyz is mapped back. Returns the copy (the caller frees it) or NULL with `why` set. */
static fsp_scan *normalised(const fsp_scan *s, double c[3], double *k, char *why, size_t whylen)
{
    fsp_scan *t;
    double r2 = 0, span;
    long n = 0, i, total = (long)s->rows * s->cols;
    int q;
    c[0] = c[1] = c[2] = 0;
    for (i = 0; i < total; i++)
        if (s->valid[i]) {
            for (q = 0; q < 3; q++)
                c[q] += s->xyz[i][q];
            n++;
        }
    if (n == 0) {
        snprintf(why, whylen, "the grid has no valid sample");
        return NULL;
    }
    for (q = 0; q < 3; q++)
        c[q] /= (double)n;
    for (i = 0; i < total; i++)
        if (s->valid[i])
            for (q = 0; q < 3; q++)
                r2 += (s->xyz[i][q] - c[q]) * (s->xyz[i][q] - c[q]);
    r2 = sqrt(r2 / (double)n);
    /* the geometric detector's test (the same span, the same range), and r2, the same
     * rms distance, divides the samples only within it */
    span = fsp_points_span((const fsp_real(*)[3])s->xyz, s->valid, total);
    if (!(span >= FSP_SPAN_MIN && span <= FSP_SPAN_MAX)) {
        snprintf(why, whylen, "xyz: the samples span %g scan units, outside %g to %g", span, FSP_SPAN_MIN,
                 FSP_SPAN_MAX);
        return NULL;
    }
    if (!(t = tool_scan_new(s->rows, s->cols))) {
        snprintf(why, whylen, "out of memory");
        return NULL;
    }
    *k = 1 / r2;
    t->has_color = s->has_color;
    t->has_cylinder = 0;
    for (i = 0; i < total; i++) {
        t->valid[i] = s->valid[i];
        for (q = 0; q < 3; q++) {
            t->xyz[i][q] = s->valid[i] ? (s->xyz[i][q] - c[q]) * *k : 0;
            t->rgb[i][q] = s->has_color ? s->rgb[i][q] : 0;
        }
    }
    return t;
}

/* xyz of a detection on the normalised copy, back in the scan's units. */
static void denormalise(tool_detection *d, const double c[3], double k)
{
    int i, q;
    for (i = 0; i < 5; i++)
        for (q = 0; q < 3; q++)
            d->found.xyz[i][q] = d->found.xyz[i][q] / k + c[q];
    for (i = 0; i < 68 && d->has68; i++)
        for (q = 0; q < 3; q++)
            d->p68[i][2 + q] = d->p68[i][2 + q] / k + c[q];
}
#endif

tool_detect_opts tool_detect_options;
static tool_detection g_last;
static int g_have_last;

/* The guide of tool_detect_guide and the grid it is for: its address and a hash of its
 * samples, so that another grid at a reused address is not taken for it. */
static tool_detection g_guide;
static const fsp_scan *g_guide_scan;
static unsigned long g_guide_hash;

/* FNV-1a over the grid's size, validity and positions. */
static unsigned long scan_hash(const fsp_scan *s)
{
    unsigned long h = 2166136261UL;
    long i, n = (long)s->rows * s->cols;
    size_t b;
    const unsigned char *p;
    h = (h ^ (unsigned long)s->rows) * 16777619UL;
    h = (h ^ (unsigned long)s->cols) * 16777619UL;
    for (i = 0; i < n; i++) {
        h = (h ^ (unsigned long)(s->valid[i] != 0)) * 16777619UL;
        if (!s->valid[i])
            continue;
        p = (const unsigned char *)s->xyz[i];
        for (b = 0; b < sizeof s->xyz[i]; b++)
            h = ((h ^ p[b]) * 16777619UL) & 0xffffffffUL;
    }
    return h;
}

void tool_detect_guide(const tool_detection *d, const fsp_scan *scan)
{
    g_guide_scan = NULL;
    if (!d || !scan || d->used != TOOL_DETECTOR_DLIB || !d->has68)
        return;
    g_guide = *d;
    g_guide_scan = scan;
    g_guide_hash = scan_hash(scan);
}

#ifdef FSP_HAVE_DLIB
static const tool_detection *guide_for(const fsp_scan *scan)
{
    if (!g_guide_scan || g_guide_scan != scan || scan_hash(scan) != g_guide_hash)
        return NULL;
    return &g_guide;
}
#endif

int tool_detect_would_use_dlib(const tool_detect_opts *o)
{
#ifdef FSP_HAVE_DLIB
    tool_detector d = o ? o->detector : TOOL_DETECTOR_AUTO;
    FILE *f;
    if (d == TOOL_DETECTOR_DLIB)
        return 1;
    if (d != TOOL_DETECTOR_AUTO)
        return 0;
    if (g_dlib_tried && !g_loading)
        return g_dlib != NULL;
    if (!(f = fopen(tool_dlib_model_path(), "rb")))
        return 0;
    fclose(f);
    return 1;
#else
    (void)o;
    return 0;
#endif
}

void tool_detect_finish(void)
{
#ifdef FSP_HAVE_DLIB
    if (g_loading) {
        pthread_join(g_loader, NULL);
        g_loading = 0;
    }
    if (g_warming) {
        pthread_join(g_warmer, NULL);
        g_warming = 0;
    }
#endif
}

void tool_detect_preload(const tool_detect_opts *o)
{
#ifdef FSP_HAVE_DLIB
    if (g_dlib_tried || !tool_detect_would_use_dlib(o))
        return;
    g_dlib_tried = 1;
    if (pthread_create(&g_loader, NULL, loader, NULL) == 0)
        g_loading = 1;
    else
        g_dlib_tried = 0; /* loaded when first needed instead */
#else
    (void)o;
#endif
}

void tool_detect_warm(const tool_detect_opts *o, int color)
{
#ifdef FSP_HAVE_DLIB
    if (g_warming || g_renderer || !tool_detect_would_use_dlib(o))
        return;
    g_warm_color = color && !(o && o->no_color);
    g_warming = 1; /* before the thread starts: its renderer_get reads it */
    if (pthread_create(&g_warmer, NULL, warmer, NULL) != 0)
        g_warming = 0;
#else
    (void)o;
    (void)color;
#endif
}

int tool_detect_option(int argc, char **argv, int *i)
{
    if (!strcmp(argv[*i], "--refine-points")) {
        if (*i + 1 >= argc || tool_refine_parse(argv[*i + 1], &tool_detect_options.refine) != 0) {
            tool_error("--refine-points: '%s' is not none, eyes, mouth, nose or all", *i + 1 < argc ? argv[*i + 1] : "");
            return -1;
        }
        ++*i;
        return 1;
    }
    if (strcmp(argv[*i], "--detector"))
        return 0;
    if (*i + 1 >= argc || tool_detector_parse(argv[*i + 1], &tool_detect_options.detector) != 0) {
        tool_error("--detector: '%s' is not dlib, geometric or auto", *i + 1 < argc ? argv[*i + 1] : "");
        return -1;
    }
    ++*i;
    return 1;
}

const tool_detection *tool_detect_last(void)
{
    return g_have_last ? &g_last : NULL;
}

int tool_detect(tool_detection *out, const fsp_scan *scan, const tool_detect_opts *o, const char *what)
{
    return tool_detect_hinted(out, scan, o, what, NULL);
}

int tool_detect_hinted(tool_detection *out, const fsp_scan *scan, const tool_detect_opts *o, const char *what,
                       const char *hint)
{
    char why[700] = "";
    tool_detection d;
    tool_detector want = o ? o->detector : TOOL_DETECTOR_AUTO;
    tool_detect_opts none;
    memset(&d, 0, sizeof d);
    if (!o) {
        memset(&none, 0, sizeof none);
        o = &none;
    }
#ifdef FSP_HAVE_DLIB
    /* The first detection of the run, while the model still loads: this thread's first
     * large draw now, instead of after the wait (see warm_draw). */
    if (want != TOOL_DETECTOR_GEOMETRIC && !g_predrawn && still_loading()) {
        char tmp[300];
        g_predrawn = 1;
        if (renderer_get(tmp, sizeof tmp)) {
            tool_time_mark("render: first draw");
            warm_draw(scan->rows, scan->cols, scan->has_color && !o->no_color, &g_shot);
            tool_time_mark("render: first draw done");
        }
    }
    if (want == TOOL_DETECTOR_AUTO && !dlib_get()) {
        static int warned;
        snprintf(d.note, sizeof d.note, "auto: dlib's model is not available (%.200s)", g_dlib_err);
        if (!warned++)
            tool_error("warning: --detector auto: dlib's model is not available (%s); the geometric "
                       "detector finds the points", g_dlib_err);
        want = TOOL_DETECTOR_GEOMETRIC;
    }
    if (want != TOOL_DETECTOR_GEOMETRIC) {
        double c[3], k = 1;
        fsp_scan *unit = normalised(scan, c, &k, why, sizeof why);
        int r = unit ? dlib_points(&d, unit, o, guide_for(scan), c, k, why, sizeof why) : 1;
        free(unit);
        if (r == 0)
            denormalise(&d, c, k);
        if (r == 0 && d.score < TOOL_DLIB_MIN_SCORE) {
            snprintf(why, sizeof why, "dlib's best face in %d views scores %.2f, under the %.2f it takes", d.views,
                     d.score, TOOL_DLIB_MIN_SCORE);
            r = 1;
        }
        if (r != 0) {
            tool_error("%s: the characteristic points were not found: detector dlib: %s; %s", what, why,
                       hint ? hint : "give them with --landmarks FILE.fsl, or try --detector geometric");
            return -1;
        }
        *out = g_last = d;
        g_have_last = 1;
        return 0;
    }
#else
    if (want == TOOL_DETECTOR_DLIB) {
        tool_error("%s: --detector dlib: this facerender was built without dlib (config.mk found no "
                   "libdlib-dev); use --detector geometric or --landmarks FILE.fsl", what);
        return -1;
    }
    snprintf(d.note, sizeof d.note, "this build has no dlib");
#endif
    if (geometric(&d, scan, o, why, sizeof why) != 0) {
        tool_error("%s: the characteristic points were not found: detector geometric: %s; %s", what, why,
                   hint ? hint : "give them with --landmarks FILE.fsl");
        return -1;
    }
    *out = g_last = d;
    g_have_last = 1;
    return 0;
}
