/* tools/features/heatmap.c — the fit error as a colour map on the scan: per-sample
 * distances, a small z-buffered rasteriser for the scan's grid, a scale bar with a 5 x 7
 * bitmap font, and the PNG. Drawn here rather than through OSMesa so that the picture is
 * the same on every driver and its colours are exactly the map's, times a grey shade. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "facespline/render.h"
#include "heatmap.h"

/* viridis (matplotlib, van der Walt & Smith) at t = 0, 1/8, ..., 1. */
static const double viridis[9][3] = {
    { 0.267004, 0.004874, 0.329415 }, { 0.282327, 0.140926, 0.457517 },
    { 0.229739, 0.322361, 0.545706 }, { 0.172719, 0.448791, 0.557885 },
    { 0.127568, 0.566949, 0.550556 }, { 0.157851, 0.683765, 0.501686 },
    { 0.369214, 0.788888, 0.382914 }, { 0.678489, 0.863742, 0.189503 },
    { 0.993248, 0.906157, 0.143936 },
};

void tool_heatmap_colour(double t, double rgb[3])
{
    double x;
    int i, k;
    if (!(t > 0))
        t = 0;
    if (t > 1)
        t = 1;
    x = t * 8;
    i = (int)x;
    if (i > 7)
        i = 7;
    x -= i;
    for (k = 0; k < 3; k++)
        rgb[k] = viridis[i][k] + (viridis[i + 1][k] - viridis[i][k]) * x;
}

void tool_heatmap_distances(double *dist, const fsp_mask *mask, const fsp_scan *scan,
                            const fsp_params *params, tool_progress *prog)
{
    fsp_real world[3 * FSP_REFINE_MAX_CPS];
    int r, c;
    if (mask->noverlays > 0)
        fsp_refine_resolve(mask, world);
    for (r = 0; r < scan->rows; r++) {
        for (c = 0; c < scan->cols; c++) {
            int i = r * scan->cols + c, k;
            fsp_real u = params->uw[i][0], w = params->uw[i][1], pt[FSP_MASK_DIM], d = 0, dc;
            if (!scan->valid[i]) {
                dist[i] = -1;
                continue;
            }
            fsp_mask_eval(mask, u, w, pt, NULL, NULL);
            for (k = 0; k < 3; k++)
                d += (pt[k] - scan->xyz[i][k]) * (pt[k] - scan->xyz[i][k]);
            d = sqrt(d);
            dc = fsp_fit_project_world(mask, world, scan->xyz[i], &u, &w);
            dist[i] = dc < d ? dc : d;
        }
        if (prog)
            tool_progress_step(prog, r + 1, "distances");
    }
}

double tool_heatmap_scan_size(const fsp_scan *scan)
{
    double lo[3] = { HUGE_VAL, HUGE_VAL, HUGE_VAL }, hi[3] = { -HUGE_VAL, -HUGE_VAL, -HUGE_VAL }, s = 0;
    int i, k, any = 0;
    for (i = 0; i < scan->rows * scan->cols; i++)
        if (scan->valid[i]) {
            any = 1;
            for (k = 0; k < 3; k++) {
                lo[k] = scan->xyz[i][k] < lo[k] ? scan->xyz[i][k] : lo[k];
                hi[k] = scan->xyz[i][k] > hi[k] ? scan->xyz[i][k] : hi[k];
            }
        }
    if (!any)
        return 0;
    for (k = 0; k < 3; k++)
        s += (hi[k] - lo[k]) * (hi[k] - lo[k]);
    return sqrt(s);
}

/* The valid distances sorted into a malloc'ed array (*n of them), or NULL. */
static double *sorted_distances(const double *dist, const fsp_scan *scan, int *n)
{
    int i, m = 0, total = scan->rows * scan->cols;
    double *v = malloc((size_t)(total > 0 ? total : 1) * sizeof *v);
    if (!v)
        return NULL;
    for (i = 0; i < total; i++)
        if (dist[i] >= 0)
            v[m++] = dist[i];
    qsort(v, (size_t)m, sizeof *v, tool_cmp_double);
    *n = m;
    return v;
}

static double percentile(const double *sorted, int n, double p)
{
    return n > 0 ? sorted[(int)(p * (n - 1))] : 0;
}

double tool_heatmap_default_max(const double *dist, const fsp_scan *scan)
{
    int n = 0;
    double *v = sorted_distances(dist, scan, &n), m, floor_ = 1e-6 * tool_heatmap_scan_size(scan);
    m = v ? percentile(v, n, 0.99) : 0;
    free(v);
    if (m < floor_)
        m = floor_;
    return m > 0 ? m : 1;
}

/* ---- the bitmap font: 5 x 7 glyphs, rows top down, bit 4 the leftmost column ---- */

static const char font_chars[] = "0123456789.-+e";
static const unsigned char font[][7] = {
    { 0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E }, { 0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E },
    { 0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F }, { 0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E },
    { 0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02 }, { 0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E },
    { 0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E }, { 0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08 },
    { 0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E }, { 0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C },
    { 0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C }, { 0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00 },
    { 0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00 }, { 0x00, 0x00, 0x0E, 0x11, 0x1F, 0x10, 0x0E },
};
#define FONT_SCALE 2
#define FONT_ADVANCE (6 * FONT_SCALE)

static void put(unsigned char *rgba, int x, int y, const unsigned char col[3])
{
    if (x < 0 || y < 0 || x >= TOOL_HEATMAP_WIDTH || y >= TOOL_HEATMAP_HEIGHT)
        return;
    memcpy(rgba + 4 * ((size_t)y * TOOL_HEATMAP_WIDTH + (size_t)x), col, 3);
    rgba[4 * ((size_t)y * TOOL_HEATMAP_WIDTH + (size_t)x) + 3] = 255;
}

/* Writes text with its top-left corner at (x, y); characters outside the font are spaces. */
static void draw_text(unsigned char *rgba, int x, int y, const char *s)
{
    static const unsigned char black[3] = { 0, 0, 0 };
    for (; *s; s++, x += FONT_ADVANCE) {
        const char *p = strchr(font_chars, *s);
        int gy, gx, sy, sx;
        if (!p || !*s)
            continue;
        for (gy = 0; gy < 7; gy++)
            for (gx = 0; gx < 5; gx++)
                if (font[p - font_chars][gy] & (0x10 >> gx))
                    for (sy = 0; sy < FONT_SCALE; sy++)
                        for (sx = 0; sx < FONT_SCALE; sx++)
                            put(rgba, x + gx * FONT_SCALE + sx, y + gy * FONT_SCALE + sy, black);
    }
}

/* A round tick step (1, 2 or 5 times a power of ten) giving 2 to 10 intervals up to max. */
static double tick_step(double max)
{
    double p = pow(10.0, floor(log10(max)));
    static const double mult[3] = { 0.1, 0.2, 0.5 };
    int i;
    for (i = 0; i < 3; i++)
        if (max / (mult[i] * p) <= 10.0 * (1 + 1e-9))
            return mult[i] * p;
    return p;
}

/* The label of tick value v for ticks `step` apart: as many decimals as the step needs,
 * or an exponent for very small or large values. */
static void tick_label(char *out, size_t cap, double v, double step)
{
    int dec = (int)ceil(-log10(step) - 1e-9);
    if (v == 0)
        snprintf(out, cap, "0");
    else if (step < 1e-4 || step >= 1e5)
        snprintf(out, cap, "%.1e", v);
    else
        snprintf(out, cap, "%.*f", dec > 0 ? dec : 0, v);
}

static void draw_scale(unsigned char *rgba, double max)
{
    static const unsigned char black[3] = { 0, 0, 0 };
    const int x0 = TOOL_HEATMAP_FACE + 14, x1 = x0 + 22, top = 36, bottom = TOOL_HEATMAP_HEIGHT - 36;
    double step = tick_step(max), v;
    int x, y, k;
    for (y = top; y <= bottom; y++) {
        double rgb[3];
        unsigned char c[3];
        tool_heatmap_colour((double)(bottom - y) / (bottom - top), rgb);
        for (k = 0; k < 3; k++)
            c[k] = (unsigned char)(rgb[k] * 255.0 + 0.5);
        for (x = x0; x < x1; x++)
            put(rgba, x, y, c);
    }
    for (x = x0 - 1; x <= x1; x++) {
        put(rgba, x, top - 1, black);
        put(rgba, x, bottom + 1, black);
    }
    for (y = top - 1; y <= bottom + 1; y++) {
        put(rgba, x0 - 1, y, black);
        put(rgba, x1, y, black);
    }
    for (k = 0; (v = k * step) <= max * (1 + 1e-9); k++) {
        char label[32];
        int ty = bottom - (int)floor(v / max * (bottom - top) + 0.5);
        for (x = x1; x < x1 + 5; x++) {
            put(rgba, x, ty, black);
            put(rgba, x, ty + 1, black);
        }
        tick_label(label, sizeof label, v, step);
        draw_text(rgba, x1 + 12, ty + 1 - 7 * FONT_SCALE / 2, label);
    }
}

/* ---- the face: the scan's grid seen from the front ---- */

typedef struct vert {
    double x, y, z;   /* pixels right, pixels down, depth towards the viewer */
    double n[3];      /* normal in the view's axes */
    double d;         /* distance */
} vert;

/* Rasterises triangle (a, b, c) into the supersampled buffers, nearest surface winning. */
static void draw_triangle(float *rgb, double *zbuf, int side, const vert *a, const vert *b,
                          const vert *c, double max)
{
    static const double light[3] = { -0.45, 0.50, 0.74 };
    double area = (b->x - a->x) * (c->y - a->y) - (c->x - a->x) * (b->y - a->y), ll;
    int x0, x1, y0, y1, x, y, k;
    if (area == 0 || !isfinite(area))
        return;
    ll = sqrt(light[0] * light[0] + light[1] * light[1] + light[2] * light[2]);
    x0 = (int)floor(fmin(a->x, fmin(b->x, c->x)));
    x1 = (int)ceil(fmax(a->x, fmax(b->x, c->x)));
    y0 = (int)floor(fmin(a->y, fmin(b->y, c->y)));
    y1 = (int)ceil(fmax(a->y, fmax(b->y, c->y)));
    x0 = x0 < 0 ? 0 : x0;
    y0 = y0 < 0 ? 0 : y0;
    x1 = x1 > side - 1 ? side - 1 : x1;
    y1 = y1 > side - 1 ? side - 1 : y1;
    for (y = y0; y <= y1; y++)
        for (x = x0; x <= x1; x++) {
            double px = x + 0.5, py = y + 0.5, l0, l1, l2, z, n[3], nl, shade, d, col[3];
            size_t at = (size_t)y * (size_t)side + (size_t)x;
            l0 = ((b->x - px) * (c->y - py) - (c->x - px) * (b->y - py)) / area;
            l1 = ((c->x - px) * (a->y - py) - (a->x - px) * (c->y - py)) / area;
            l2 = 1 - l0 - l1;
            if (l0 < 0 || l1 < 0 || l2 < 0)
                continue;
            z = l0 * a->z + l1 * b->z + l2 * c->z;
            if (!(z > zbuf[at]))
                continue;
            zbuf[at] = z;
            for (k = 0; k < 3; k++)
                n[k] = l0 * a->n[k] + l1 * b->n[k] + l2 * c->n[k];
            nl = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            shade = nl > 0 ? (n[0] * light[0] + n[1] * light[1] + n[2] * light[2]) / (nl * ll) : 1;
            shade = 0.22 + 0.78 * (shade > 0 ? shade : 0);
            d = l0 * a->d + l1 * b->d + l2 * c->d;
            tool_heatmap_colour(d / max, col);
            for (k = 0; k < 3; k++)
                rgb[3 * at + (size_t)k] = (float)(col[k] * shade);
        }
}

/* The area-weighted normals of the scan's triangles at each sample, in world axes. */
static void grid_normals(double (*nrm)[3], const fsp_scan *s)
{
    int i, j, k, t;
    memset(nrm, 0, (size_t)s->rows * (size_t)s->cols * sizeof *nrm);
    for (i = 0; i + 1 < s->rows; i++)
        for (j = 0; j + 1 < s->cols; j++) {
            int a = i * s->cols + j, b = a + 1, c = a + s->cols, d = c + 1, tri[2][3], m = 0;
            int va = s->valid[a], vb = s->valid[b], vc = s->valid[c], vd = s->valid[d];
            if (va && vb && vc && vd) {
                tri[0][0] = a; tri[0][1] = c; tri[0][2] = b;
                tri[1][0] = b; tri[1][1] = c; tri[1][2] = d;
                m = 2;
            } else if (va + vb + vc + vd == 3) {
                int q = 0, v[4] = { a, b, d, c }, ok[4];
                ok[0] = va; ok[1] = vb; ok[2] = vd; ok[3] = vc;
                for (k = 0; k < 4; k++)
                    if (ok[k])
                        tri[0][q++] = v[k];
                m = 1;
            }
            for (t = 0; t < m; t++) {
                const fsp_real *p0 = s->xyz[tri[t][0]], *p1 = s->xyz[tri[t][1]], *p2 = s->xyz[tri[t][2]];
                double e1[3], e2[3], fn[3];
                for (k = 0; k < 3; k++) {
                    e1[k] = p1[k] - p0[k];
                    e2[k] = p2[k] - p0[k];
                }
                fn[0] = e1[1] * e2[2] - e1[2] * e2[1];
                fn[1] = e1[2] * e2[0] - e1[0] * e2[2];
                fn[2] = e1[0] * e2[1] - e1[1] * e2[0];
                for (k = 0; k < 3; k++) {
                    nrm[tri[t][0]][k] += fn[k];
                    nrm[tri[t][1]][k] += fn[k];
                    nrm[tri[t][2]][k] += fn[k];
                }
            }
        }
}

static double dot3(const fsp_real a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

int tool_heatmap_draw(unsigned char *rgba, const fsp_mask *mask, const fsp_scan *scan,
                      const double *dist, double max, const char *mask_path)
{
    enum { SS = 2, SIDE = SS * TOOL_HEATMAP_FACE };
    fsp_camera cam;
    fsp_result r = fsp_camera_frame_mask(&cam, mask);
    int n = scan->rows * scan->cols, i, j, k, x, y, cells = 0;
    double lo[2] = { HUGE_VAL, HUGE_VAL }, hi[2] = { -HUGE_VAL, -HUGE_VAL }, ax[3][3], scale, cx, cy;
    vert *v;
    double (*nrm)[3];
    float *rgb;
    double *zbuf;
    if (r != FSP_OK) {
        tool_error("%s: the mask gives no front view: %s", mask_path, fsp_result_string(r));
        return -1;
    }
    for (k = 0; k < 3; k++) {
        ax[0][k] = cam.x[k];
        ax[1][k] = cam.y[k];
        ax[2][k] = cam.z[k];
    }
    for (i = 0; i < n; i++)
        if (scan->valid[i])
            for (k = 0; k < 2; k++) {
                double p = dot3(scan->xyz[i], ax[k]);
                lo[k] = p < lo[k] ? p : lo[k];
                hi[k] = p > hi[k] ? p : hi[k];
            }
    v = malloc((size_t)n * sizeof *v);
    nrm = malloc((size_t)n * sizeof *nrm);
    rgb = malloc((size_t)SIDE * SIDE * 3 * sizeof *rgb);
    zbuf = malloc((size_t)SIDE * SIDE * sizeof *zbuf);
    if (!v || !nrm || !rgb || !zbuf) {
        tool_error("out of memory");
        free(v), free(nrm), free(rgb), free(zbuf);
        return -1;
    }
    /* The samples' extent across the view fills 92 % of the square. */
    scale = 0.92 * SIDE / fmax(hi[0] - lo[0], hi[1] - lo[1]);
    if (!isfinite(scale))
        scale = 1;
    cx = 0.5 * (lo[0] + hi[0]);
    cy = 0.5 * (lo[1] + hi[1]);
    grid_normals(nrm, scan);
    for (i = 0; i < n; i++) {
        if (!scan->valid[i])
            continue;
        v[i].x = 0.5 * SIDE + (dot3(scan->xyz[i], ax[0]) - cx) * scale;
        v[i].y = 0.5 * SIDE - (dot3(scan->xyz[i], ax[1]) - cy) * scale;
        v[i].z = dot3(scan->xyz[i], ax[2]);
        for (k = 0; k < 3; k++)
            v[i].n[k] = nrm[i][0] * ax[k][0] + nrm[i][1] * ax[k][1] + nrm[i][2] * ax[k][2];
        /* Two-sided: the grid's winding need not face the viewer. */
        if (v[i].n[2] < 0)
            for (k = 0; k < 3; k++)
                v[i].n[k] = -v[i].n[k];
        v[i].d = dist[i];
    }
    for (i = 0; i < SIDE * SIDE; i++) {
        zbuf[i] = -HUGE_VAL;
        rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = 1.0f;
    }
    for (i = 0; i + 1 < scan->rows; i++)
        for (j = 0; j + 1 < scan->cols; j++) {
            int a = i * scan->cols + j, b = a + 1, c = a + scan->cols, d = c + 1;
            int va = scan->valid[a], vb = scan->valid[b], vc = scan->valid[c], vd = scan->valid[d];
            if (va && vb && vc && vd) {
                draw_triangle(rgb, zbuf, SIDE, &v[a], &v[c], &v[b], max);
                draw_triangle(rgb, zbuf, SIDE, &v[b], &v[c], &v[d], max);
                cells++;
            } else if (va + vb + vc + vd == 3) {
                int q = 0, t[3], id[4] = { a, b, d, c }, ok[4];
                ok[0] = va; ok[1] = vb; ok[2] = vd; ok[3] = vc;
                for (k = 0; k < 4; k++)
                    if (ok[k])
                        t[q++] = id[k];
                draw_triangle(rgb, zbuf, SIDE, &v[t[0]], &v[t[1]], &v[t[2]], max);
                cells++;
            }
        }
    free(v);
    free(nrm);
    free(zbuf);
    if (!cells) {
        tool_error("%s: the scan has no cell of three valid samples to draw", mask_path);
        free(rgb);
        return -1;
    }
    memset(rgba, 255, (size_t)TOOL_HEATMAP_WIDTH * TOOL_HEATMAP_HEIGHT * 4);
    for (y = 0; y < TOOL_HEATMAP_FACE; y++)
        for (x = 0; x < TOOL_HEATMAP_FACE; x++)
            for (k = 0; k < 3; k++) {
                double s = 0;
                int sy, sx;
                for (sy = 0; sy < SS; sy++)
                    for (sx = 0; sx < SS; sx++)
                        s += rgb[3 * ((size_t)(SS * y + sy) * SIDE + (size_t)(SS * x + sx)) + (size_t)k];
                s = s / (SS * SS) * 255.0 + 0.5;
                rgba[4 * ((size_t)y * TOOL_HEATMAP_WIDTH + (size_t)x) + (size_t)k] =
                    (unsigned char)(s > 255 ? 255 : s < 0 ? 0 : s);
            }
    free(rgb);
    draw_scale(rgba, max);
    return 0;
}

int tool_heatmap_write(const char *out, const fsp_mask *mask, const char *mask_path,
                       const fsp_scan *scan, const char *scan_path, const fsp_params *params,
                       double max, int quiet)
{
    size_t n = (size_t)scan->rows * (size_t)scan->cols;
    double *dist = malloc((n ? n : 1) * sizeof *dist), *sorted, median, size;
    unsigned char *rgba = malloc((size_t)TOOL_HEATMAP_WIDTH * TOOL_HEATMAP_HEIGHT * 4);
    fsp_image img;
    fsp_png_desc pd;
    fsp_diag diag = { 0, 0, -1, "", "" };
    tool_progress prog;
    tool_out o;
    fsp_result r;
    int m = 0, given = max > 0;
    if (!dist || !rgba) {
        tool_error("out of memory");
        goto fail;
    }
    tool_progress_begin(&prog, scan->rows, quiet);
    tool_heatmap_distances(dist, mask, scan, params, &prog);
    tool_progress_end(&prog);
    if (!(sorted = sorted_distances(dist, scan, &m))) {
        tool_error("out of memory");
        goto fail;
    }
    median = percentile(sorted, m, 0.5);
    free(sorted);
    size = tool_heatmap_scan_size(scan);
    if (m == 0) {
        tool_error("%s: no valid sample to draw", scan_path);
        goto fail;
    }
    /* A mask of another scan, or in other units, would give one flat colour: say so. */
    if (!(median <= 0.25 * size)) {
        tool_error("%s does not lie on %s: the median distance %g is more than a quarter of "
                   "the scan's size %g (a mask of another scan, or in other units?)",
                   mask_path, scan_path, median, size);
        goto fail;
    }
    if (!given)
        max = tool_heatmap_default_max(dist, scan);
    if (tool_heatmap_draw(rgba, mask, scan, dist, max, mask_path) != 0)
        goto fail;
    free(dist);
    dist = NULL;
    img.width = TOOL_HEATMAP_WIDTH;
    img.height = TOOL_HEATMAP_HEIGHT;
    img.kind = FSP_PIXEL_U8;
    img.rgba = rgba;
    img.z = NULL;
    pd.compression = 6;
    if (tool_out_open(&o, out) != 0)
        goto fail;
    r = fsp_png_encode(&img, &pd, tool_out_sink, &o, &diag);
    if (r != FSP_OK) {
        tool_error("%s: %s", out, r == FSP_E_IO ? tool_out_error(&o) : diag.message);
        tool_out_abort(&o);
        goto fail;
    }
    if (tool_out_commit(&o) != 0)
        goto fail;
    free(rgba);
    if (!quiet)
        fprintf(stderr, "%s: %s: distance 0 (violet) to %g (yellow)%s\n", tool_name, tool_esc(out), max,
                given ? "" : ", the 99th percentile");
    return 0;
fail:
    free(dist);
    free(rgba);
    return -1;
}
