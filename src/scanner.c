/* src/scanner.c — the virtual cylindrical scanner: mesh to range grid, the head frame
 * (vertical axis and facing direction) and the face window. */
#include <assert.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "facespline/scanner.h"
#include "facespline/solve.h"
#include "solve_int.h"
#include "text_int.h"

#define PI 3.141592653589793
#define TWO_PI 6.283185307179586

/* Grid nodes this close (in barycentric terms, or grid units for the bounding box) to a
 * triangle count as inside: a scan's border vertices lie on the grid's border only up to
 * the rounding of their stored coordinates. */
#define EDGE_EPS 1e-4

static fsp_real wrap_angle(fsp_real a)
{
    while (a > PI)
        a -= TWO_PI;
    while (a <= -PI)
        a += TWO_PI;
    return a;
}

static fsp_real dot3(const fsp_real a[3], const fsp_real b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross3(fsp_real out[3], const fsp_real a[3], const fsp_real b[3])
{
    fsp_real c[3];
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
    memcpy(out, c, sizeof c);
}

static int normalize3(fsp_real v[3])
{
    fsp_real n = sqrt(dot3(v, v));
    if (!(n > 0) || !isfinite(n))
        return -1;
    v[0] /= n;
    v[1] /= n;
    v[2] /= n;
    return 0;
}

/* A point in frame coordinates. */
static void to_local(const fsp_head_frame *f, const fsp_real p[3], fsp_real out[3])
{
    fsp_real d[3];
    d[0] = p[0] - f->origin[0];
    d[1] = p[1] - f->origin[1];
    d[2] = p[2] - f->origin[2];
    out[0] = dot3(d, f->x);
    out[1] = dot3(d, f->y);
    out[2] = dot3(d, f->z);
}

/* The grid: row g at height ytop + g dy, column h at angle th0 + h dth about f's axis. */
typedef struct raster_grid {
    int rows, cols;
    fsp_real ytop, dy, th0, dth;
} raster_grid;

/* What raster leaves in xyz: the surface point in frame or in mesh coordinates, or only
 * the radius from the axis (in xyz[i][0]). */
enum { OUT_FRAME, OUT_MESH, OUT_RADIUS };

/* Rasterises every triangle in (angle, height) about f's axis into the scan, already
 * reset to g's size, keeping the outermost hit per sample. FSP_E_TOO_LARGE (diag filled)
 * as soon as the samples tested would pass the work limit: the scan is then reset. */
static fsp_result raster(fsp_scan *scan, fsp_real (*st)[2], const fsp_mesh *mesh,
                         const fsp_head_frame *f, const raster_grid *gr, int out,
                         fsp_diag *diag)
{
    int rows = gr->rows, cols = gr->cols, i, tri;
    double work = 0, budget = (double)FSP_SCANNER_MAX_OVERDRAW * rows * cols +
                              4.0 * mesh->ntriangles;
    scan->has_cylinder = 1;
    scan->cylinder[0] = gr->ytop;
    scan->cylinder[1] = gr->dy;
    scan->cylinder[2] = gr->th0;
    scan->cylinder[3] = gr->dth;
    scan->has_color = out != OUT_RADIUS && mesh->has_colors && mesh->colors;
    if (st)
        memset(st, 0, sizeof st[0] * (size_t)rows * (size_t)cols);
    /* The radius found so far per sample is kept in xyz[i][0] until the end. */
    for (tri = 0; tri < mesh->ntriangles; tri++) {
        fsp_real a[3], y[3], r[3], gmin, gmax, hmin, hmax, den;
        int k, g, h, g0, g1, h0, h1;
        for (k = 0; k < 3; k++) {
            fsp_real l[3];
            to_local(f, mesh->positions[mesh->triangles[tri][k]], l);
            a[k] = (wrap_angle(atan2(l[0], l[2])) - gr->th0) / gr->dth; /* column coordinate */
            y[k] = (l[1] - gr->ytop) / gr->dy;                          /* row coordinate */
            r[k] = sqrt(l[0] * l[0] + l[2] * l[2]);
        }
        if (fabs(a[0] - a[1]) * gr->dth > 3.14159 || fabs(a[1] - a[2]) * gr->dth > 3.14159 ||
            fabs(a[0] - a[2]) * gr->dth > 3.14159)
            continue; /* straddles the seam behind the head */
        den = (y[1] - y[2]) * (a[0] - a[2]) + (a[2] - a[1]) * (y[0] - y[2]);
        if (!(fabs(den) > 1e-300))
            continue;
        gmin = fmin(y[0], fmin(y[1], y[2]));
        gmax = fmax(y[0], fmax(y[1], y[2]));
        hmin = fmin(a[0], fmin(a[1], a[2]));
        hmax = fmax(a[0], fmax(a[1], a[2]));
        if (gmax < 0 || hmax < 0 || gmin > rows - 1 || hmin > cols - 1)
            continue;
        g0 = (int)ceil(fmax(gmin, 0.0) - EDGE_EPS);
        g1 = (int)floor(fmin(gmax, (fsp_real)(rows - 1)) + EDGE_EPS);
        h0 = (int)ceil(fmax(hmin, 0.0) - EDGE_EPS);
        h1 = (int)floor(fmin(hmax, (fsp_real)(cols - 1)) + EDGE_EPS);
        if (g1 >= g0 && h1 >= h0)
            work += (double)(g1 - g0 + 1) * (double)(h1 - h0 + 1);
        if (work > budget) {
            fsp_scan_reset(scan, rows, cols);
            return fspi_diag_index(diag, tri, fspi_diag_fail(diag, FSP_E_TOO_LARGE, 0, "triangles",
                "up to triangle %d they cover the %d x %d scan over %d times (large overlapping "
                "triangles?): the scanner's work limit", tri + 1, rows, cols,
                FSP_SCANNER_MAX_OVERDRAW));
        }
        for (g = g0; g <= g1; g++)
            for (h = h0; h <= h1; h++) {
                fsp_real l0 = ((y[1] - y[2]) * (h - a[2]) + (a[2] - a[1]) * (g - y[2])) / den;
                fsp_real l1 = ((y[2] - y[0]) * (h - a[2]) + (a[0] - a[2]) * (g - y[2])) / den;
                fsp_real l2 = 1 - l0 - l1, rr;
                int idx = g * cols + h;
                if (l0 < -EDGE_EPS || l1 < -EDGE_EPS || l2 < -EDGE_EPS)
                    continue;
                rr = l0 * r[0] + l1 * r[1] + l2 * r[2];
                if (scan->valid[idx] && scan->xyz[idx][0] >= rr)
                    continue;
                scan->valid[idx] = 1;
                scan->xyz[idx][0] = rr;
                if (st && mesh->has_texcoords && mesh->texcoords)
                    for (k = 0; k < 2; k++)
                        st[idx][k] = l0 * mesh->texcoords[mesh->triangles[tri][0]][k] +
                                     l1 * mesh->texcoords[mesh->triangles[tri][1]][k] +
                                     l2 * mesh->texcoords[mesh->triangles[tri][2]][k];
                if (scan->has_color)
                    for (k = 0; k < 3; k++)
                        scan->rgb[idx][k] = (float)(l0 * mesh->colors[mesh->triangles[tri][0]][k] +
                                                    l1 * mesh->colors[mesh->triangles[tri][1]][k] +
                                                    l2 * mesh->colors[mesh->triangles[tri][2]][k]);
            }
    }
    if (out == OUT_RADIUS)
        return FSP_OK;
    for (i = 0; i < rows * cols; i++) {
        fsp_real rr = scan->xyz[i][0], th = gr->th0 + gr->dth * (i % cols);
        fsp_real l[3];
        if (!scan->valid[i])
            continue;
        l[0] = rr * sin(th);
        l[1] = gr->ytop + gr->dy * (i / cols);
        l[2] = rr * cos(th);
        if (out == OUT_FRAME) {
            memcpy(scan->xyz[i], l, sizeof l);
        } else {
            int k;
            for (k = 0; k < 3; k++)
                scan->xyz[i][k] = f->origin[k] + l[0] * f->x[k] + l[1] * f->y[k] + l[2] * f->z[k];
        }
    }
    return FSP_OK;
}

/* 1 when vertex i of m lies at a height along f's y within [lo, hi] (f's origin ignored). */
static int in_band(const fsp_mesh *m, const fsp_head_frame *f, int i, fsp_real lo, fsp_real hi)
{
    fsp_real h = dot3(m->positions[i], f->y);
    return !(h < lo) && !(h > hi); /* a NaN is kept, for the caller's finiteness checks */
}

/* Least-squares circle through the (x, z) in frame f (whose origin is ignored) of the
 * vertices at heights lo..hi along f's y: x² + z² + D x + E z + F = 0. The centre in f's
 * (x, z). */
static fsp_result circle_centre(const fsp_mesh *m, const fsp_head_frame *f, fsp_real lo,
                                fsp_real hi, fsp_real *cx, fsp_real *cz)
{
    fsp_real a[9] = { 0 }, b[3] = { 0 }, sx = 0, sz = 0, scale = 0;
    int i, n = 0;
    for (i = 0; i < m->nvertices; i++) {
        if (!in_band(m, f, i, lo, hi))
            continue;
        sx += dot3(m->positions[i], f->x);
        sz += dot3(m->positions[i], f->z);
        n++;
    }
    if (n < 3)
        return FSP_E_DEGENERATE;
    sx /= n;
    sz /= n;
    for (i = 0; i < m->nvertices; i++) {
        fsp_real x = dot3(m->positions[i], f->x) - sx, z = dot3(m->positions[i], f->z) - sz;
        if (!in_band(m, f, i, lo, hi))
            continue;
        if (fabs(x) > scale)
            scale = fabs(x);
        if (fabs(z) > scale)
            scale = fabs(z);
    }
    if (!(scale > 0) || !isfinite(scale))
        return FSP_E_DEGENERATE;
    for (i = 0; i < m->nvertices; i++) {
        fsp_real x = (dot3(m->positions[i], f->x) - sx) / scale;
        fsp_real z = (dot3(m->positions[i], f->z) - sz) / scale;
        fsp_real row[3], rhs = -(x * x + z * z);
        int j, k;
        if (!in_band(m, f, i, lo, hi))
            continue;
        row[0] = x;
        row[1] = z;
        row[2] = 1;
        for (j = 0; j < 3; j++) {
            for (k = 0; k < 3; k++)
                a[j * 3 + k] += row[j] * row[k];
            b[j] += row[j] * rhs;
        }
    }
    if (fsp_solve_cholesky(a, 3, b, 1, 1e-12, NULL, NULL) != FSP_OK)
        return FSP_E_DEGENERATE;
    *cx = sx - 0.5 * b[0] * scale;
    *cz = sz - 0.5 * b[1] * scale;
    return isfinite(*cx) && isfinite(*cz) ? FSP_OK : FSP_E_DEGENERATE;
}

/* The frame about the mesh's y axis through (ax, az) facing angle `mid` (atan2(x, z)). */
static void y_frame(fsp_head_frame *f, fsp_real ax, fsp_real az, fsp_real mid)
{
    memset(f, 0, sizeof *f);
    f->origin[0] = ax;
    f->origin[2] = az;
    f->y[1] = 1;
    f->z[0] = sin(mid);
    f->z[2] = cos(mid);
    f->x[0] = cos(mid);
    f->x[2] = -sin(mid);
}

fsp_result fsp_scan_from_mesh(fsp_scan *scan, fsp_real (*st)[2], const fsp_mesh *mesh,
                              const fsp_cylinder_desc *desc, fsp_diag *diag)
{
    fsp_cylinder_desc d;
    fsp_head_frame f;
    fsp_real ax, az, mid, ytop, ybot, th0, th1;
    raster_grid gr;
    fsp_result res;
    int rows, cols, i;
    assert(scan && mesh && mesh->positions);
    memset(&d, 0, sizeof d);
    if (desc)
        d = *desc;
    rows = d.rows ? d.rows : 200;
    cols = d.cols ? d.cols : 200;
    if (rows < 2 || rows > FSP_SCAN_MAX_ROWS || cols < 2 || cols > FSP_SCAN_MAX_COLS)
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "size", "a %d x %d grid is outside 2..512", rows, cols);
    if ((long)rows * cols > scan->capacity)
        return fspi_diag_fail(diag, FSP_E_BUFFER, 0, "size",
                             "a %d x %d grid does not fit the scan's %d samples", rows, cols,
                             scan->capacity);
    if (mesh->nvertices < 3 || mesh->ntriangles < 1)
        return fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "mesh", "the mesh has no triangle");
    ax = d.axis_x;
    az = d.axis_z;
    y_frame(&f, 0, 0, 0);
    if (d.axis_auto && circle_centre(mesh, &f, -HUGE_VAL, HUGE_VAL, &ax, &az) != FSP_OK)
        return fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "axis", "no cylinder axis fits the vertices");
    if (d.range_given) {
        mid = 0.5 * (d.theta0 + d.theta1);
    } else {
        /* The face direction: the mean direction of the vertices seen from the axis. */
        fsp_real sx = 0, sz = 0;
        for (i = 0; i < mesh->nvertices; i++) {
            fsp_real x = mesh->positions[i][0] - ax, z = mesh->positions[i][2] - az, r = sqrt(x * x + z * z);
            if (r > 0) {
                sx += x / r;
                sz += z / r;
            }
        }
        mid = atan2(sx, sz);
    }
    if (d.range_given) {
        ytop = d.y_top;
        ybot = d.y_bottom;
        th0 = d.theta0 - mid;
        th1 = d.theta1 - mid;
        if (!(d.theta1 > d.theta0) || !(ytop != ybot))
            return fspi_diag_fail(diag, FSP_E_RANGE, 0, "range", "empty height or angle range");
    } else {
        ytop = -1e300;
        ybot = 1e300;
        th0 = 1e300;
        th1 = -1e300;
        for (i = 0; i < mesh->nvertices; i++) {
            const fsp_real *p = mesh->positions[i];
            fsp_real a = wrap_angle(atan2(p[0] - ax, p[2] - az) - mid);
            if (p[1] > ytop)
                ytop = p[1];
            if (p[1] < ybot)
                ybot = p[1];
            if (a < th0)
                th0 = a;
            if (a > th1)
                th1 = a;
        }
        if (!(ytop > ybot) || !(th1 > th0))
            return fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "range", "the mesh has no height or angle extent");
    }
    y_frame(&f, ax, az, mid);
    gr.rows = rows;
    gr.cols = cols;
    gr.ytop = ytop;
    gr.dy = (ybot - ytop) / (rows - 1);
    gr.th0 = th0;
    gr.dth = (th1 - th0) / (cols - 1);
    fsp_scan_reset(scan, rows, cols);
    if ((res = raster(scan, st, mesh, &f, &gr, OUT_MESH, diag)) != FSP_OK)
        return res;
    /* The metadata gives the angles about the mesh's own z direction, as before. */
    scan->cylinder[2] = wrap_angle(th0 + mid);
    return FSP_OK;
}

/* ---- the head frame ---- */

#define HEAD_ROWS 64
#define HEAD_COLS 240

static void head_defaults(fsp_head_desc *d, const fsp_head_desc *desc)
{
    memset(d, 0, sizeof *d);
    if (desc)
        *d = *desc;
    if (d->up[0] == 0 && d->up[1] == 0 && d->up[2] == 0)
        d->up[1] = 1;
    if (d->max_roll == 0)
        d->max_roll = 0.35;
    if (d->rows == 0)
        d->rows = HEAD_ROWS;
    if (d->cols == 0)
        d->cols = HEAD_COLS;
}

size_t fsp_head_frame_work_size(const fsp_head_desc *desc)
{
    fsp_head_desc d;
    size_t n;
    head_defaults(&d, desc);
    if (d.rows < 16 || d.cols < 16)
        return 0;
    n = fsp_scan_bytes(d.rows, d.cols);
    return n ? n + 16 : 0;
}

/* Squares of the coordinates must stay finite (radii, the circle fit): FSP_E_NOT_FINITE
 * naming the first vertex with a coordinate of magnitude 1e150 or more (or NaN). */
static fsp_result coordinates_ok(const fsp_mesh *mesh, fsp_diag *diag)
{
    int k, j;
    for (k = 0; k < mesh->nvertices; k++)
        for (j = 0; j < 3; j++)
            if (!(fabs(mesh->positions[k][j]) < FSP_MESH_MAX_COORD))
                return fspi_diag_fail(diag, FSP_E_NOT_FINITE, 0, "vertex",
                                      "vertex %d: coordinate %g is not finite in the scanner's "
                                      "arithmetic (|x| < %g)", k + 1, mesh->positions[k][j], FSP_MESH_MAX_COORD);
    return FSP_OK;
}

/* A frame with unit `up` whose z is the horizontal direction at angle `phi` (measured
 * from a fixed horizontal reference, so phi turns the frame about up), origin on the
 * circle-fit axis. */
static fsp_result make_frame(fsp_head_frame *f, const fsp_mesh *mesh, const fsp_real up[3],
                             fsp_real phi)
{
    fsp_real ref[3] = { 0, 0, 1 }, side[3], cx, cz;
    int k;
    memset(f, 0, sizeof *f);
    memcpy(f->y, up, sizeof f->y);
    if (normalize3(f->y) != 0)
        return FSP_E_DEGENERATE;
    if (fabs(dot3(ref, f->y)) > 0.9) {
        ref[1] = 1;
        ref[2] = 0;
    }
    /* ref orthogonalised to up is phi = 0; side = up x ref is phi = pi / 2. */
    {
        fsp_real d = dot3(ref, f->y);
        for (k = 0; k < 3; k++)
            ref[k] -= d * f->y[k];
    }
    normalize3(ref);
    cross3(side, f->y, ref);
    for (k = 0; k < 3; k++)
        f->z[k] = cos(phi) * ref[k] + sin(phi) * side[k];
    cross3(f->x, f->y, f->z);
    if (circle_centre(mesh, f, -HUGE_VAL, HUGE_VAL, &cx, &cz) != FSP_OK)
        return FSP_E_DEGENERATE;
    for (k = 0; k < 3; k++)
        f->origin[k] = cx * f->x[k] + cz * f->z[k];
    return FSP_OK;
}

/* The full-turn coarse scan of radii about f. */
static fsp_result radius_scan(fsp_scan *s, const fsp_mesh *mesh, const fsp_head_frame *f,
                              int rows, int cols, fsp_diag *diag)
{
    fsp_scan_window w;
    raster_grid gr;
    if (fsp_scanner_full_window(&w, mesh, f, cols) != FSP_OK)
        return FSP_E_DEGENERATE;
    fsp_scan_reset(s, rows, cols);
    gr.rows = rows;
    gr.cols = cols;
    gr.ytop = w.y_top;
    gr.dy = (w.y_bottom - w.y_top) / (rows - 1);
    gr.th0 = w.theta0;
    gr.dth = (w.theta1 - w.theta0) / (cols - 1);
    return raster(s, NULL, mesh, f, &gr, OUT_RADIUS, diag);
}

/* Mirror asymmetry of a full-turn radius grid about the vertical plane through the
 * half-column s / 2 (and s / 2 + cols / 2): the mean |r(c) - r(s - c)| over pairs where
 * both are valid, divided by the mean radius; *pairs counts them. */
static fsp_real asymmetry(const fsp_scan *s, int sum, long *pairs)
{
    int g, c, cols = s->cols, m0 = (sum % cols + cols) % cols;
    fsp_real acc = 0, racc = 0;
    long n = 0;
    /* The partner m = (sum - c) mod cols falls by one as c rises: m0 - c up to c = m0,
     * m0 + cols - c after. The pairs with m > c are c < m0 - c and m0 < c < m0 + cols - c,
     * taken in rising c as before (the same sums in the same order). */
    for (g = 0; g < s->rows; g++) {
        const int base = g * cols;
        const unsigned char *val = s->valid + base;
        fsp_real(*x)[3] = s->xyz + base;
        for (c = 0; 2 * c < m0; c++) {
            int m = m0 - c;
            if (!val[c] || !val[m])
                continue;
            acc += fabs(x[c][0] - x[m][0]);
            racc += x[c][0] + x[m][0];
            n++;
        }
        for (c = m0 + 1; 2 * c < m0 + cols; c++) {
            int m = m0 + cols - c;
            if (!val[c] || !val[m])
                continue;
            acc += fabs(x[c][0] - x[m][0]);
            racc += x[c][0] + x[m][0];
            n++;
        }
    }
    *pairs = n;
    return n ? acc / (racc / (2.0 * (fsp_real)n)) / (fsp_real)n : 1e300;
}

/* Mirror asymmetry for every half-column sum 0..cols-1 (sums k and k + cols give the same
 * plane); a plane that few pairs straddle (the edge of a pre-cut scan) gets 1e300, so it
 * cannot win on luck. */
static void mirror_profile(const fsp_scan *s, fsp_real *v)
{
    long np[FSP_SCAN_MAX_COLS], most = 0;
    int k, cols = s->cols;
    for (k = 0; k < cols; k++) {
        v[k] = asymmetry(s, k, &np[k]);
        if (np[k] > most)
            most = np[k];
    }
    for (k = 0; k < cols; k++)
        if (np[k] * 2 < most)
            v[k] = 1e300;
}

/* The cyclic distance between half-column sums a and b, modulo cols. */
static fsp_real sum_distance(fsp_real a, fsp_real b, int cols)
{
    fsp_real d = fmod(fabs(a - b), (fsp_real)cols);
    return d > cols / 2.0 ? cols - d : d;
}

/* The best sum within `reach` of `near` (any sum when reach < 0), refined by a parabola
 * through its neighbours. */
static fsp_real best_mirror(const fsp_real *v, int cols, fsp_real near, fsp_real reach,
                            fsp_real *best_value)
{
    int k, best = -1;
    fsp_real a, b, c, den, off;
    for (k = 0; k < cols; k++)
        if ((reach < 0 || sum_distance(k, near, cols) <= reach) && (best < 0 || v[k] < v[best]))
            best = k;
    *best_value = v[best];
    a = v[(best + cols - 1) % cols];
    b = v[best];
    c = v[(best + 1) % cols];
    den = a - 2 * b + c;
    off = den > 0 && a < 1e299 && c < 1e299 ? 0.5 * (a - c) / den : 0;
    if (off > 0.5)
        off = 0.5;
    if (off < -0.5)
        off = -0.5;
    return best + off;
}

/* Up to `max` local minima of the profile, best first, at least `apart` sums apart. */
static int mirror_candidates(const fsp_real *v, int cols, fsp_real apart, fsp_real *out, int max)
{
    int n = 0, k, j;
    fsp_real vals[4];
    for (k = 0; k < cols; k++) {
        fsp_real here = v[k];
        int ok = here < 1e299, pos;
        for (j = 1; ok && j <= (int)apart; j++)
            if (v[(k + j) % cols] < here || v[(k + cols - j) % cols] < here)
                ok = 0;
        if (!ok)
            continue;
        for (pos = n; pos > 0 && vals[pos - 1] > here; pos--)
            ;
        if (pos >= max)
            continue;
        for (j = (n < max ? n : max - 1); j > pos; j--) {
            vals[j] = vals[j - 1];
            out[j] = out[j - 1];
        }
        vals[pos] = here;
        out[pos] = k;
        if (n < max)
            n++;
    }
    return n;
}

/* How far the profile at column c sticks out of the chord between columns c - k and
 * c + k over the rows where all three are valid (the nose, in front): the third most, so
 * that one or two rows do not decide it (a stray sliver of a mesh behind the head stood
 * out 5 cm in a single row of a random ICT identity, beyond its nose's 1.4 cm, and turned
 * its frame to face backwards); the nose spans more rows than that at any grid the search
 * uses (16 rows and more). */
static fsp_real protrusion(const fsp_scan *s, int c)
{
    int cols = s->cols, g, kk;
    fsp_real best = -1e300;
    for (kk = 1; kk <= 3; kk++) {
        int k = kk * cols / 36; /* 10, 20 and 30 degrees */
        int a = ((c - k) % cols + cols) % cols, b = (c + k) % cols;
        fsp_real top[3] = { -1e300, -1e300, -1e300 };
        for (g = 0; g < s->rows; g++) {
            int i = g * cols;
            fsp_real p;
            if (!s->valid[i + c] || !s->valid[i + a] || !s->valid[i + b])
                continue;
            p = s->xyz[i + c][0] - 0.5 * (s->xyz[i + a][0] + s->xyz[i + b][0]);
            if (p > top[0]) {
                top[2] = top[1];
                top[1] = top[0];
                top[0] = p;
            } else if (p > top[1]) {
                top[2] = top[1];
                top[1] = p;
            } else if (p > top[2])
                top[2] = p;
        }
        if (top[2] > best)
            best = top[2];
    }
    return best;
}

/* The facing angle (about the reference of make_frame for `up`) of the most symmetric
 * vertical plane within `reach` half-column sums of the plane at angle `near` (anywhere
 * when reach < 0), on the protruding side. */
static fsp_result find_facing(fsp_real *phi, fsp_real *value, fsp_scan *s, const fsp_mesh *mesh,
                              const fsp_real up[3], int rows, int cols, fsp_real near,
                              fsp_real reach)
{
    fsp_head_frame f;
    fsp_real v[FSP_SCAN_MAX_COLS], sum, front, dth = TWO_PI / cols;
    int c0, c1;
    if (make_frame(&f, mesh, up, 0) != FSP_OK || radius_scan(s, mesh, &f, rows, cols, NULL) != FSP_OK)
        return FSP_E_DEGENERATE;
    if (fsp_scan_count_valid(s) < 3 * rows)
        return FSP_E_DEGENERATE;
    mirror_profile(s, v);
    sum = best_mirror(v, cols, 2 * (near + PI) / dth, reach, value);
    if (!(*value < 1e299))
        return FSP_E_DEGENERATE;
    /* The plane holds the half-columns sum / 2 and sum / 2 + cols / 2; column c is at
     * angle -pi + c dth about the frame's reference. */
    c0 = ((int)floor(sum / 2 + 0.5)) % cols;
    c1 = (c0 + cols / 2) % cols;
    front = protrusion(s, c0) >= protrusion(s, c1) ? sum / 2 : sum / 2 + cols / 2;
    *phi = wrap_angle(-PI + front * dth);
    return FSP_OK;
}

/* From the plane near `phi0`: turns up about the facing direction while the symmetry
 * improves, halving the step (the asymmetry is smooth in the lean near its minimum).
 * Gives the best up, facing angle and asymmetry. */
static void search_roll(fsp_real up_out[3], fsp_real *phi_out, fsp_real *value_out, fsp_scan *s,
                        const fsp_mesh *mesh, const fsp_real up[3], fsp_real phi0,
                        const fsp_head_desc *d)
{
    fsp_head_frame f;
    fsp_real step = d->max_roll / 4, roll = 0, best_roll = 0, best_value, best_phi, reach;
    int k, j;
    reach = d->cols / 24.0; /* 15 degrees of plane */
    memcpy(up_out, up, sizeof(fsp_real[3]));
    *phi_out = phi0;
    if (find_facing(&best_phi, &best_value, s, mesh, up, d->rows, d->cols, phi0, reach) != FSP_OK) {
        *value_out = 1e300;
        return;
    }
    make_frame(&f, mesh, up, best_phi);
    for (k = 0; k < 12 && step > 4e-3 && d->max_roll > 0; k++) {
        int sgn, moved = 0;
        for (sgn = -1; sgn <= 1; sgn += 2) {
            fsp_real r = roll + sgn * step, u[3], ph, v;
            if (fabs(r) > d->max_roll)
                continue;
            for (j = 0; j < 3; j++)
                u[j] = cos(r) * f.y[j] + sin(r) * f.x[j];
            if (find_facing(&ph, &v, s, mesh, u, d->rows, d->cols, best_phi, reach) == FSP_OK &&
                v < best_value) {
                best_value = v;
                best_roll = r;
                moved = 1;
            }
        }
        if (moved)
            roll = best_roll;
        else
            step /= 2;
    }
    for (j = 0; j < 3; j++)
        up_out[j] = cos(best_roll) * f.y[j] + sin(best_roll) * f.x[j];
    if (find_facing(phi_out, value_out, s, mesh, up_out, d->rows, d->cols, best_phi, reach) != FSP_OK)
        *value_out = 1e300;
}

fsp_result fsp_head_frame_find(fsp_head_frame *frame, const fsp_mesh *mesh,
                               const fsp_head_desc *desc, void *work, size_t work_size,
                               fsp_diag *diag)
{
    fsp_head_desc d;
    fsp_scan s;
    fsp_head_frame f;
    fsp_real up[3], best_up[3], best_phi = 0, best_value = 1e300, cand[3], v[FSP_SCAN_MAX_COLS];
    size_t need;
    fsp_result r;
    int k, n;
    assert(frame && mesh);
    head_defaults(&d, desc);
    if (d.rows < 16 || d.cols < 16 || d.rows > FSP_SCAN_MAX_ROWS || d.cols > FSP_SCAN_MAX_COLS ||
        !(d.max_roll >= 0 && d.max_roll < 1.2) || !isfinite(d.up[0] + d.up[1] + d.up[2]))
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "desc", "head search sizes or roll out of range");
    need = fsp_head_frame_work_size(&d);
    if (!work || work_size < need)
        return fspi_diag_fail(diag, FSP_E_BUFFER, 0, "work", "the work memory holds %zu of %zu bytes",
                             work ? work_size : 0, need);
    if (mesh->nvertices < 3 || mesh->ntriangles < 1 || !mesh->positions || !mesh->triangles)
        return fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "mesh", "the mesh has no triangle");
    memcpy(up, d.up, sizeof up);
    if (normalize3(up) != 0)
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "up", "the up direction is zero");
    if ((r = coordinates_ok(mesh, diag)) != FSP_OK)
        return r;
    {
        fsp_real span = fsp_points_span((const fsp_real(*)[3])mesh->positions, NULL, mesh->nvertices);
        if (!(span >= FSP_SPAN_MIN && span <= FSP_SPAN_MAX))
            return fspi_diag_fail(diag, FSP_E_RANGE, 0, "xyz", "the vertices span %g mesh units, outside %g to %g",
                                 span, FSP_SPAN_MIN, FSP_SPAN_MAX);
    }
    fsp_scan_init(&s, d.rows, d.cols, work, work_size);
    memcpy(best_up, up, sizeof up);
    /* Candidate planes: the best local minima of the asymmetry with the mesh's own up. A
     * head leaning sideways can look more symmetric about its coronal plane than about
     * its sagittal one until the lean is undone, so each candidate gets its lean searched
     * and the most symmetric result wins. */
    r = make_frame(&f, mesh, up, 0);
    if (r == FSP_OK && (r = radius_scan(&s, mesh, &f, d.rows, d.cols, diag)) == FSP_E_TOO_LARGE)
        return r;
    if (r != FSP_OK || fsp_scan_count_valid(&s) < 3 * d.rows)
        return fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "axis",
                             "no vertical axis and facing direction fit the mesh");
    mirror_profile(&s, v);
    n = mirror_candidates(v, d.cols, d.cols / 12.0, cand, 2);
    for (k = 0; k < n; k++) {
        fsp_real u[3], ph, val, near = -PI + cand[k] / 2 * TWO_PI / d.cols;
        search_roll(u, &ph, &val, &s, mesh, up, near, &d);
        if (val < best_value) {
            best_value = val;
            best_phi = ph;
            memcpy(best_up, u, sizeof u);
        }
    }
    if (!(best_value < 1e299) || make_frame(&f, mesh, best_up, best_phi) != FSP_OK)
        return fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "axis",
                             "no vertical axis and facing direction fit the mesh");
    *frame = f;
    return FSP_OK;
}

fsp_result fsp_head_frame_centre(fsp_head_frame *frame, const fsp_mesh *mesh, fsp_real y_low,
                                 fsp_real y_high, fsp_diag *diag)
{
    fsp_real cx, cz, o[3];
    fsp_result r;
    int k, n = 0;
    assert(frame && mesh);
    if (!(y_low < y_high))
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "band", "heights %g .. %g are not a band",
                             y_low, y_high);
    if (!mesh->positions)
        return fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "mesh", "the mesh has no vertex");
    if ((r = coordinates_ok(mesh, diag)) != FSP_OK)
        return r;
    for (k = 0; k < mesh->nvertices; k++)
        n += in_band(mesh, frame, k, y_low, y_high);
    if (n < 3 || circle_centre(mesh, frame, y_low, y_high, &cx, &cz) != FSP_OK)
        return fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "band",
                             "%d vertices at heights %g .. %g: no circle fits them", n, y_low,
                             y_high);
    for (k = 0; k < 3; k++)
        o[k] = cx * frame->x[k] + cz * frame->z[k];
    memcpy(frame->origin, o, sizeof o);
    return FSP_OK;
}

/* ---- windows ---- */

fsp_result fsp_scanner_full_window(fsp_scan_window *win, const fsp_mesh *mesh,
                                   const fsp_head_frame *frame, int cols)
{
    fsp_real top = -1e300, bottom = 1e300;
    int i;
    assert(win && mesh && frame);
    if (cols < 2)
        return FSP_E_RANGE;
    for (i = 0; i < mesh->nvertices; i++) {
        fsp_real l[3];
        to_local(frame, mesh->positions[i], l);
        if (l[1] > top)
            top = l[1];
        if (l[1] < bottom)
            bottom = l[1];
    }
    if (!(top > bottom) || !isfinite(top - bottom))
        return FSP_E_DEGENERATE;
    win->y_top = top;
    win->y_bottom = bottom;
    win->theta0 = -PI;
    win->theta1 = PI - TWO_PI / cols;
    return FSP_OK;
}

static int window_ok(const fsp_scan_window *w)
{
    return isfinite(w->y_top) && isfinite(w->y_bottom) && isfinite(w->theta0) &&
           isfinite(w->theta1) && w->y_top != w->y_bottom && w->theta1 > w->theta0 &&
           w->theta1 - w->theta0 < TWO_PI;
}

fsp_result fsp_scanner_scan(fsp_scan *scan, fsp_real (*st)[2], const fsp_mesh *mesh,
                            const fsp_head_frame *frame, const fsp_scan_window *win,
                            int rows, int cols, fsp_diag *diag)
{
    raster_grid gr;
    assert(scan && mesh && frame && win);
    if (rows < 2 || rows > FSP_SCAN_MAX_ROWS || cols < 2 || cols > FSP_SCAN_MAX_COLS)
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "size", "a %d x %d grid is outside 2..%d",
                             rows, cols, FSP_SCAN_MAX_ROWS);
    if (!window_ok(win))
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "window", "an empty or non-finite window");
    if ((long)rows * cols > scan->capacity)
        return fspi_diag_fail(diag, FSP_E_BUFFER, 0, "size",
                             "a %d x %d grid does not fit the scan's %d samples", rows, cols,
                             scan->capacity);
    if (mesh->nvertices < 3 || mesh->ntriangles < 1 || !mesh->positions)
        return fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "mesh", "the mesh has no triangle");
    gr.rows = rows;
    gr.cols = cols;
    gr.ytop = win->y_top;
    gr.dy = (win->y_bottom - win->y_top) / (rows - 1);
    gr.th0 = win->theta0;
    gr.dth = (win->theta1 - win->theta0) / (cols - 1);
    fsp_scan_reset(scan, rows, cols);
    return raster(scan, st, mesh, frame, &gr, OUT_FRAME, diag);
}

void fsp_scan_window_to_grid(const fsp_scan_window *g, int rows, int cols, fsp_real y,
                             fsp_real theta, fsp_real *row, fsp_real *col)
{
    *row = (y - g->y_top) / (g->y_bottom - g->y_top) * (rows - 1);
    *col = (theta - g->theta0) / (g->theta1 - g->theta0) * (cols - 1);
}

void fsp_scan_window_from_grid(const fsp_scan_window *g, int rows, int cols, fsp_real row,
                               fsp_real col, fsp_real *y, fsp_real *theta)
{
    *y = g->y_top + row / (rows - 1) * (g->y_bottom - g->y_top);
    *theta = g->theta0 + col / (cols - 1) * (g->theta1 - g->theta0);
}

fsp_result fsp_scan_window_cells(fsp_scan_window *win, const fsp_scan_window *grid, int rows,
                                 int cols, int r0, int r1, int c0, int c1)
{
    fsp_scan_window w;
    assert(win && grid);
    if (rows < 2 || cols < 2 || r0 < 0 || r1 <= r0 || r1 >= rows || c0 < 0 || c1 <= c0 ||
        c1 >= cols)
        return FSP_E_RANGE;
    fsp_scan_window_from_grid(grid, rows, cols, r0, c0, &w.y_top, &w.theta0);
    fsp_scan_window_from_grid(grid, rows, cols, r1, c1, &w.y_bottom, &w.theta1);
    *win = w;
    return FSP_OK;
}

/* The 3-D point of grid position (row, col) of `scan` (in `grid`): the scan's own point
 * there, or where its four samples are missing (an eye opening modelled as a hole) the
 * point at that height and angle at the radius of the nearest valid sample of its row. */
static int window_point(const fsp_scan *scan, const fsp_scan_window *grid, fsp_real row,
                        fsp_real col, fsp_real p[3])
{
    fsp_real y, th;
    int g = (int)floor(row + 0.5), k;
    if (fsp_scan_point(scan, row, col, p))
        return 1;
    if (g < 0 || g >= scan->rows)
        return 0;
    fsp_scan_window_from_grid(grid, scan->rows, scan->cols, row, col, &y, &th);
    for (k = 1; k < scan->cols; k++) {
        int side;
        for (side = -1; side <= 1; side += 2) {
            int h = (int)floor(col + 0.5) + side * k;
            const fsp_real *q;
            fsp_real r;
            if (h < 0 || h >= scan->cols || !scan->valid[g * scan->cols + h])
                continue;
            q = scan->xyz[g * scan->cols + h];
            r = sqrt(q[0] * q[0] + q[2] * q[2]);
            p[0] = r * sin(th);
            p[1] = y;
            p[2] = r * cos(th);
            return 1;
        }
    }
    return 0;
}

/* The lowest height (in the direction from the eyes to the mouth) to which the face's
 * front reaches below the mouth: going down the scan's rows from one cell below the
 * mouth corners, the last row before the first one where fewer than half of the columns
 * between the mouth corners hold a sample at least half as far from the axis as the
 * mouth's row does. That is the chin's underside, where the rays pass under the chin to
 * the neck (on the ICT-FaceKit heads its front lies about 0.3 of the mouth's distance from
 * the axis), or the end of a neck cut short, where they meet nothing or the mesh's inside
 * near the axis (0.02-0.03 of it). `from` when the front goes on to the scan's last row. */
static fsp_real surface_end(const fsp_scan *scan, const fsp_scan_window *grid, fsp_real mouth_row,
                            fsp_real start_row, int c0, int c1, fsp_real from)
{
    fsp_real rad[FSP_SCAN_MAX_COLS], ref, y, th;
    int g, h, n = 0, gm = (int)floor(mouth_row + 0.5), g0 = (int)ceil(start_row);
    if (c0 < 0)
        c0 = 0;
    if (c1 > scan->cols - 1)
        c1 = scan->cols - 1;
    if (gm < 0 || gm >= scan->rows || c1 < c0)
        return from;
    for (h = c0; h <= c1; h++)
        if (scan->valid[gm * scan->cols + h]) {
            const fsp_real *q = scan->xyz[gm * scan->cols + h];
            rad[n++] = sqrt(q[0] * q[0] + q[2] * q[2]);
        }
    if (n == 0)
        return from;
    ref = fspi_select_kth(rad, n, n / 2);
    for (g = g0 < 0 ? 0 : g0; g < scan->rows; g++) {
        int on = 0;
        for (h = c0; h <= c1; h++)
            if (scan->valid[g * scan->cols + h]) {
                const fsp_real *q = scan->xyz[g * scan->cols + h];
                on += sqrt(q[0] * q[0] + q[2] * q[2]) >= 0.5 * ref;
            }
        if (2 * on < c1 - c0 + 1) {
            if (g == 0)
                return from;
            fsp_scan_window_from_grid(grid, scan->rows, scan->cols, g - 1, 0, &y, &th);
            return y;
        }
    }
    return from;
}

fsp_result fsp_scan_window_from_landmarks(fsp_scan_window *win, const fsp_scan *scan,
                                          const fsp_scan_window *grid, const fsp_landmarks *lm,
                                          fsp_diag *diag)
{
    fsp_real y[FSP_FEATURE_COUNT], th[FSP_FEATURE_COUNT], pe[2][3], eye, mouth, unit, down,
        centre, spacing, width;
    fsp_scan_window w;
    fsp_result r;
    int f, rows, cols;
    assert(win && scan && grid && lm);
    rows = scan->rows;
    cols = scan->cols;
    if ((r = fsp_landmarks_check(lm, rows, cols, diag)) != FSP_OK)
        return r;
    for (f = 0; f < FSP_FEATURE_COUNT; f++)
        fsp_scan_window_from_grid(grid, rows, cols, lm->row[f], lm->col[f], &y[f], &th[f]);
    if (!window_point(scan, grid, lm->row[FSP_RIGHT_EYE], lm->col[FSP_RIGHT_EYE], pe[0]) ||
        !window_point(scan, grid, lm->row[FSP_LEFT_EYE], lm->col[FSP_LEFT_EYE], pe[1]))
        return fspi_diag_fail(diag, FSP_E_LANDMARKS, 0, "window",
                             "no scanned surface in the eyes' rows to measure the eye distance on");
    /* One row of the canonical mask's parameter cells, a third of the eye distance: the
     * eyes are 3 columns apart (w = 5, 8 of 13), and the cells are square. */
    unit = sqrt((pe[1][0] - pe[0][0]) * (pe[1][0] - pe[0][0]) +
                (pe[1][1] - pe[0][1]) * (pe[1][1] - pe[0][1]) +
                (pe[1][2] - pe[0][2]) * (pe[1][2] - pe[0][2])) / 3.0;
    eye = 0.5 * (y[FSP_RIGHT_EYE] + y[FSP_LEFT_EYE]);
    mouth = 0.5 * (y[FSP_RIGHT_MOUTH] + y[FSP_LEFT_MOUTH]);
    down = eye > mouth ? -1 : 1; /* the sign of the heights from the eyes to the mouth */
    w.y_top = eye - down * 4 * unit;
    w.y_bottom = mouth + down * 3 * unit;
    {
        /* the window ends at the chin where the face's front ends sooner */
        fsp_real rm = 0.5 * (lm->row[FSP_RIGHT_MOUTH] + lm->row[FSP_LEFT_MOUTH]), rs, cs, end;
        int c0 = (int)ceil(fmin(lm->col[FSP_RIGHT_MOUTH], lm->col[FSP_LEFT_MOUTH]));
        int c1 = (int)floor(fmax(lm->col[FSP_RIGHT_MOUTH], lm->col[FSP_LEFT_MOUTH]));
        fsp_scan_window_to_grid(grid, rows, cols, mouth + down * unit, 0, &rs, &cs);
        end = surface_end(scan, grid, rm, rs, c0, c1, w.y_bottom);
        if (down * (end - w.y_bottom) < 0)
            w.y_bottom = end;
    }
    centre = 0.25 * (th[0] + th[1] + th[2] + th[3]);
    spacing = 0.5 * ((th[FSP_LEFT_EYE] - th[FSP_RIGHT_EYE]) + (th[FSP_LEFT_MOUTH] - th[FSP_RIGHT_MOUTH]));
    width = spacing * 13.0 / 3.0;
    w.theta0 = centre - 0.5 * width;
    w.theta1 = centre + 0.5 * width;
    if (!window_ok(&w))
        return fspi_diag_fail(diag, FSP_E_LANDMARKS, 0, "window",
                             "the characteristic points give an empty window");
    *win = w;
    return FSP_OK;
}

fsp_result fsp_scan_window_clip(fsp_scan_window *win, const fsp_scan *scan,
                                const fsp_scan_window *grid)
{
    fsp_real ylo = 1e300, yhi = -1e300, tlo = 1e300, thi = -1e300;
    /* A sample on the window's edge counts as inside it despite rounding. */
    fsp_real ey = 1e-6 * fabs(grid->y_bottom - grid->y_top) / (scan->rows > 1 ? scan->rows - 1 : 1);
    fsp_real et = 1e-6 * (grid->theta1 - grid->theta0) / (scan->cols > 1 ? scan->cols - 1 : 1);
    fsp_real wy_hi = fmax(win->y_top, win->y_bottom) + ey, wy_lo = fmin(win->y_top, win->y_bottom) - ey;
    fsp_scan_window w = *win;
    int g, h;
    for (g = 0; g < scan->rows; g++)
        for (h = 0; h < scan->cols; h++) {
            fsp_real y, t;
            if (!scan->valid[g * scan->cols + h])
                continue;
            fsp_scan_window_from_grid(grid, scan->rows, scan->cols, g, h, &y, &t);
            if (y < wy_lo || y > wy_hi || t < win->theta0 - et || t > win->theta1 + et)
                continue;
            ylo = fmin(ylo, y);
            yhi = fmax(yhi, y);
            tlo = fmin(tlo, t);
            thi = fmax(thi, t);
        }
    if (!(yhi > ylo) || !(thi > tlo))
        return FSP_E_DEGENERATE;
    if (w.y_top > w.y_bottom) {
        w.y_top = fmin(w.y_top, yhi);
        w.y_bottom = fmax(w.y_bottom, ylo);
    } else {
        w.y_top = fmax(w.y_top, ylo);
        w.y_bottom = fmin(w.y_bottom, yhi);
    }
    w.theta0 = fmax(w.theta0, tlo);
    w.theta1 = fmin(w.theta1, thi);
    *win = w;
    return FSP_OK;
}
