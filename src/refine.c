/* src/refine.c — refinement overlays of the mask (include/facespline/refine.h): layout,
 * local frames, evaluation of the overlays' sum, and their least-squares fit. */
#include <assert.h>
#include <math.h>
#include <string.h>

#include "facespline/refine.h"
#include "facespline/solve.h"
#include "closest_int.h"
#include "solve_int.h"
#include "text_int.h"
#include "vec_int.h"

static const struct {
    const char *name;
    int level;
    int rect[4];
} regions[] = {
    { "mouth", 1, { 5, 9, 3, 10 } },
    { "mouth", 2, { 6, 8, 4, 9 } },
    { "eyes", 1, { 2, 6, 3, 10 } },
    { "eyes", 2, { 3, 5, 3, 10 } },
};

int fsp_refine_region_rect(const char *name, int level, int rect[4])
{
    size_t k;
    for (k = 0; k < sizeof regions / sizeof regions[0]; k++)
        if (!strcmp(regions[k].name, name) && regions[k].level == level) {
            memcpy(rect, regions[k].rect, sizeof regions[k].rect);
            return 1;
        }
    return 0;
}

static int name_ok(const char *name)
{
    size_t i, n = strlen(name);
    if (n == 0 || n >= FSP_NAME_MAX)
        return 0;
    for (i = 0; i < n; i++) {
        char c = name[i];
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
              c == '_' || c == '-'))
            return 0;
    }
    return 1;
}

int fsp_refine_cp_count(const fsp_mask *mask)
{
    int k, n = 0;
    for (k = 0; k < mask->noverlays; k++)
        n += mask->overlays[k].rows * mask->overlays[k].cols;
    return n;
}

fsp_result fsp_refine_add(fsp_mask *mask, const char *name, int level, const int rect[4],
                          fsp_diag *diag)
{
    fsp_overlay o;
    int k, used = fsp_refine_cp_count(mask);
    if (!name_ok(name))
        return fspi_diag_fail(diag, FSP_E_SYNTAX, 0, "overlay",
                              "overlay name must be 1..%d characters of [A-Za-z0-9_-]",
                              FSP_NAME_MAX - 1);
    if (level < 1 || level > FSP_REFINE_MAX_LEVEL)
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "overlay", "overlay '%s': level %d is outside 1..%d",
                              name, level, FSP_REFINE_MAX_LEVEL);
    memset(&o, 0, sizeof o);
    strcpy(o.name, name);
    o.level = level;
    o.u0 = rect[0];
    o.u1 = rect[1];
    o.w0 = rect[2];
    o.w1 = rect[3];
    if (o.u0 < 0 || o.u1 > (int)FSP_MASK_UMAX || o.w0 < 0 || o.w1 > (int)FSP_MASK_WMAX ||
        o.u0 >= o.u1 || o.w0 >= o.w1)
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "overlay",
                              "overlay '%s': spans u [%d, %d] w [%d, %d] are not inside [0, 10] x [0, 13]",
                              name, o.u0, o.u1, o.w0, o.w1);
    o.rows = ((o.u1 - o.u0) << level) - 3;
    o.cols = ((o.w1 - o.w0) << level) - 3;
    if (o.rows < 1 || o.cols < 1)
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "overlay",
                              "overlay '%s': spans u [%d, %d] w [%d, %d] at level %d leave no free control point",
                              name, o.u0, o.u1, o.w0, o.w1, level);
    if (mask->noverlays >= FSP_REFINE_MAX)
        return fspi_diag_fail(diag, FSP_E_TOO_LARGE, 0, "overlay", "more than %d overlays",
                              FSP_REFINE_MAX);
    if (used + o.rows * o.cols > FSP_REFINE_MAX_CPS)
        return fspi_diag_fail(diag, FSP_E_TOO_LARGE, 0, "overlay",
                              "overlay '%s': %d control points, more than the %d left of %d",
                              name, o.rows * o.cols, FSP_REFINE_MAX_CPS - used, FSP_REFINE_MAX_CPS);
    for (k = 0; k < mask->noverlays; k++)
        if (!strcmp(mask->overlays[k].name, name) && mask->overlays[k].level == level)
            return fspi_diag_fail(diag, FSP_E_DUPLICATE, 0, "overlay",
                                  "overlay '%s' level %d given twice", name, level);
    o.first = used;
    memset(mask->ocp[used], 0, sizeof mask->ocp[0] * (size_t)(o.rows * o.cols));
    mask->overlays[mask->noverlays++] = o;
    return FSP_OK;
}

void fsp_refine_clear(fsp_mask *mask)
{
    mask->noverlays = 0;
    memset(mask->overlays, 0, sizeof mask->overlays);
    memset(mask->ocp, 0, sizeof mask->ocp);
}

static fsp_real step(const fsp_overlay *o)
{
    return 1.0 / (fsp_real)(1 << o->level);
}

void fsp_refine_greville(const fsp_overlay *o, int i, int j, fsp_real *u, fsp_real *w)
{
    fsp_real h = step(o);
    *u = (fsp_real)o->u0 + (fsp_real)(i + 2) * h;
    *w = (fsp_real)o->w0 + (fsp_real)(j + 2) * h;
}

static void frame_from(const fsp_real du[3], const fsp_real dw[3], fsp_real f[3][3]);

void fsp_refine_frame(const fsp_mask *mask, fsp_real u, fsp_real w, fsp_real f[3][3])
{
    fsp_surface s;
    fsp_real du[FSP_MASK_DIM], dw[FSP_MASK_DIM];
    fsp_mask_surface(mask, &s);
    fsp_surface_eval(&s, u, w, NULL, du, dw);
    frame_from(du, dw, f);
}

static void to_world(fsp_real f[3][3], const fsp_real o[3], fsp_real d[3])
{
    int c;
    for (c = 0; c < 3; c++)
        d[c] = o[0] * f[0][c] + o[1] * f[1][c] + o[2] * f[2][c];
}

static void resolve_one(const fsp_mask *mask, const fsp_overlay *o, int i, int j, fsp_real d[3])
{
    fsp_real u, w, f[3][3];
    fsp_refine_greville(o, i, j, &u, &w);
    fsp_refine_frame(mask, u, w, f);
    to_world(f, mask->ocp[o->first + i * o->cols + j], d);
}

/* Frame rows e1, e2, n from the base's partials; the identity where they collapse. */
static void frame_from(const fsp_real du[3], const fsp_real dw[3], fsp_real f[3][3])
{
    fsp_real n[3], lu, ln;
    int i;
    fspi_cross3(n, du, dw);
    lu = fspi_norm3(du);
    ln = fspi_norm3(n);
    if (!(lu > 0.0) || !(ln > 0.0)) {
        memset(f, 0, sizeof(fsp_real) * 9);
        f[0][0] = f[1][1] = f[2][2] = 1.0;
        return;
    }
    for (i = 0; i < 3; i++) {
        f[0][i] = du[i] / lu;
        f[2][i] = n[i] / ln;
    }
    fspi_cross3(f[1], f[2], f[0]);
}

/* The base's cubic basis and its derivative at t in span `span`: the closed form where
 * the span's six knots are equally spaced (the interior, as at most Greville values),
 * Cox-de Boor otherwise. */
static void base_basis(const fsp_real *knots, int span, fsp_real t, fsp_real out[8])
{
    const fsp_real *k = knots + span - 2;
    fsp_real h = k[3] - k[2];
    if (h > 0 && k[1] - k[0] == h && k[2] - k[1] == h && k[4] - k[3] == h && k[5] - k[4] == h) {
        fsp_real f = (t - k[2]) / h, g = 1.0 - f;
        out[0] = g * g * g / 6.0;
        out[1] = (3.0 * f * f * f - 6.0 * f * f + 4.0) / 6.0;
        out[2] = (-3.0 * f * f * f + 3.0 * f * f + 3.0 * f + 1.0) / 6.0;
        out[3] = f * f * f / 6.0;
        out[4] = -0.5 * g * g / h;
        out[5] = 0.5 * (3.0 * f * f - 4.0 * f) / h;
        out[6] = 0.5 * (-3.0 * f * f + 2.0 * f + 1.0) / h;
        out[7] = 0.5 * f * f / h;
        return;
    }
    fsp_bspline_basis(knots, FSP_MASK_ORDER, span, t, 1, out);
}

void fsp_refine_resolve(const fsp_mask *mask, fsp_real *world)
{
    /* Separably, as a tessellator does: the base's basis at the overlay's Greville values
     * once per row and column, the net contracted along u once per row. */
    const fsp_real *ku = fsp_mask_knots_u(), *kw = fsp_mask_knots_w();
    int k, i, j, a, c;
    for (k = 0; k < mask->noverlays; k++) {
        const fsp_overlay *o = &mask->overlays[k];
        fsp_real h = step(o), bw[2 * FSP_MASK_ORDER * (4 * 13 + 1)];
        int sw[4 * 13 + 1];
        assert(o->cols <= 4 * 13 + 1);
        for (j = 0; j < o->cols; j++) {
            fsp_real w = (fsp_real)o->w0 + (fsp_real)(j + 2) * h;
            sw[j] = fsp_bspline_span(kw, FSP_MASK_COLS, FSP_MASK_ORDER, w);
            base_basis(kw, sw[j], w, bw + 2 * FSP_MASK_ORDER * j);
        }
        for (i = 0; i < o->rows; i++) {
            fsp_real u = (fsp_real)o->u0 + (fsp_real)(i + 2) * h, bu[2 * FSP_MASK_ORDER];
            fsp_real A[FSP_MASK_COLS][3], Au[FSP_MASK_COLS][3];
            int su = fsp_bspline_span(ku, FSP_MASK_ROWS, FSP_MASK_ORDER, u), r0 = su - FSP_MASK_ORDER + 1;
            base_basis(ku, su, u, bu);
            for (c = 0; c < FSP_MASK_COLS; c++) {
                int e;
                for (e = 0; e < 3; e++) {
                    fsp_real s0 = 0.0, s1 = 0.0;
                    for (a = 0; a < FSP_MASK_ORDER; a++) {
                        s0 += bu[a] * mask->cp[r0 + a][c][e];
                        s1 += bu[FSP_MASK_ORDER + a] * mask->cp[r0 + a][c][e];
                    }
                    A[c][e] = s0;
                    Au[c][e] = s1;
                }
            }
            for (j = 0; j < o->cols; j++) {
                const fsp_real *b = bw + 2 * FSP_MASK_ORDER * j;
                fsp_real du[3] = { 0, 0, 0 }, dw[3] = { 0, 0, 0 }, f[3][3];
                int c0 = sw[j] - FSP_MASK_ORDER + 1, e;
                for (a = 0; a < FSP_MASK_ORDER; a++)
                    for (e = 0; e < 3; e++) {
                        du[e] += b[a] * Au[c0 + a][e];
                        dw[e] += b[FSP_MASK_ORDER + a] * A[c0 + a][e];
                    }
                frame_from(du, dw, f);
                to_world(f, mask->ocp[o->first + i * o->cols + j], world + 3 * (o->first + i * o->cols + j));
            }
        }
    }
}

/* The uniform cubic B-splines of spacing h over [a, a + K h] with the first three and last
 * three of the extended net left out: at t, the span s (0..K-1) and the values and first
 * two derivatives b[d][m] of the functions of free index s - 3 + m, m = 0..3. Returns 0
 * when t is outside [a, a + K h]. */
static int uniform_basis(fsp_real a, fsp_real h, int K, fsp_real t, int *span, fsp_real b[3][4])
{
    fsp_real x = (t - a) / h, f, g;
    int s;
    if (!(x >= 0.0) || !(x <= (fsp_real)K))
        return 0;
    s = (int)floor(x);
    if (s > K - 1)
        s = K - 1;
    f = x - (fsp_real)s;
    g = 1.0 - f;
    b[0][0] = g * g * g / 6.0;
    b[0][1] = (3.0 * f * f * f - 6.0 * f * f + 4.0) / 6.0;
    b[0][2] = (-3.0 * f * f * f + 3.0 * f * f + 3.0 * f + 1.0) / 6.0;
    b[0][3] = f * f * f / 6.0;
    b[1][0] = -g * g / 2.0 / h;
    b[1][1] = (3.0 * f * f - 4.0 * f) / 2.0 / h;
    b[1][2] = (-3.0 * f * f + 2.0 * f + 1.0) / 2.0 / h;
    b[1][3] = f * f / 2.0 / h;
    b[2][0] = g / (h * h);
    b[2][1] = (3.0 * f - 2.0) / (h * h);
    b[2][2] = (-3.0 * f + 1.0) / (h * h);
    b[2][3] = f / (h * h);
    *span = s;
    return 1;
}

void fsp_refine_offset(const fsp_mask *mask, const fsp_real *world, fsp_real u, fsp_real w,
                       fsp_real out[6][3])
{
    int k;
    memset(out, 0, sizeof(fsp_real) * 18);
    for (k = 0; k < mask->noverlays; k++) {
        const fsp_overlay *o = &mask->overlays[k];
        fsp_real h = step(o), bu[3][4], bw[3][4];
        int su, sw, a, b, c;
        if (!uniform_basis((fsp_real)o->u0, h, o->rows + 3, u, &su, bu) ||
            !uniform_basis((fsp_real)o->w0, h, o->cols + 3, w, &sw, bw))
            continue;
        for (a = 0; a < 4; a++) {
            int i = su - 3 + a;
            if (i < 0 || i >= o->rows)
                continue;
            for (b = 0; b < 4; b++) {
                int j = sw - 3 + b;
                fsp_real d[3];
                const fsp_real *dp;
                if (j < 0 || j >= o->cols)
                    continue;
                if (world) {
                    dp = world + 3 * (o->first + i * o->cols + j);
                } else {
                    resolve_one(mask, o, i, j, d);
                    dp = d;
                }
                for (c = 0; c < 3; c++) {
                    out[0][c] += bu[0][a] * bw[0][b] * dp[c];
                    out[1][c] += bu[1][a] * bw[0][b] * dp[c];
                    out[2][c] += bu[0][a] * bw[1][b] * dp[c];
                    out[3][c] += bu[2][a] * bw[0][b] * dp[c];
                    out[4][c] += bu[1][a] * bw[1][b] * dp[c];
                    out[5][c] += bu[0][a] * bw[2][b] * dp[c];
                }
            }
        }
    }
}

/* ---- the fit ---- */

typedef struct overlay_plan {
    const char *name;
    int level;
    int rect[4];
    int rows, cols;
} overlay_plan;

static int plan_overlays(overlay_plan *p, const fsp_refine_desc *d)
{
    int n = 0, level, r;
    static const char *const names[2] = { "mouth", "eyes" };
    int levels = d->levels ? d->levels : 1;
    for (level = 1; level <= levels; level++)
        for (r = 0; r < 2; r++)
            if (d->regions & (1 << r)) {
                p[n].name = names[r];
                p[n].level = level;
                fsp_refine_region_rect(names[r], level, p[n].rect);
                p[n].rows = ((p[n].rect[1] - p[n].rect[0]) << level) - 3;
                p[n].cols = ((p[n].rect[3] - p[n].rect[2]) << level) - 3;
                n++;
            }
    return n;
}

static size_t align8(size_t n)
{
    return (n + 7) & ~(size_t)7;
}

static fsp_result check_desc(const fsp_refine_desc *d, fsp_diag *diag)
{
    if (d->regions & ~(FSP_REFINE_MOUTH | FSP_REFINE_EYES))
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "regions", "unknown region bits 0x%x",
                              (unsigned)d->regions);
    if (d->levels < 0 || d->levels > FSP_REFINE_MAX_LEVEL)
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "levels", "levels %d is outside 1..%d",
                              d->levels, FSP_REFINE_MAX_LEVEL);
    if (!isfinite(d->smooth))
        return fspi_diag_fail(diag, FSP_E_NOT_FINITE, 0, "smooth", "smooth is not finite");
    return FSP_OK;
}

/* The work memory: the band, the right-hand sides (n x 3), per sample its parameters
 * (2), residual (3), weight (1), a scratch value for the median (1), and the overlays'
 * model-space control points (fsp_refine_resolve's) for the projections, and per stencil
 * centre of the smoothness term its stiffening and the fold guard's mark. */
static size_t layout(const fsp_scan *scan, const overlay_plan *p, int np, size_t off[9])
{
    size_t band = 0, n = 0, nst = 0, ns = (size_t)scan->rows * (size_t)scan->cols;
    int k;
    for (k = 0; k < np; k++) {
        size_t m = (size_t)(p[k].rows * p[k].cols), bw = (size_t)(3 * p[k].cols + 3);
        size_t st = (size_t)((p[k].rows + 2) * (p[k].cols + 2));
        if (m * (bw + 1) > band)
            band = m * (bw + 1);
        if (m > n)
            n = m;
        if (st > nst)
            nst = st;
    }
    off[0] = 0;
    off[1] = off[0] + align8(band * sizeof(fsp_real));
    off[2] = off[1] + align8(n * 3 * sizeof(fsp_real));
    off[3] = off[2] + align8(ns * 2 * sizeof(fsp_real));
    off[4] = off[3] + align8(ns * 3 * sizeof(fsp_real));
    off[5] = off[4] + align8(ns * sizeof(fsp_real));
    off[6] = off[5] + align8(ns * sizeof(fsp_real));
    off[7] = off[6] + align8((size_t)FSP_REFINE_MAX_CPS * 3 * sizeof(fsp_real));
    off[8] = off[7] + align8(nst * sizeof(fsp_real));
    return off[8] + align8(nst);
}

size_t fsp_refine_workspace_size(const fsp_scan *scan, const fsp_refine_desc *desc)
{
    overlay_plan p[FSP_REFINE_MAX];
    size_t off[9];
    if (check_desc(desc, NULL) != FSP_OK)
        return 0;
    return layout(scan, p, plan_overlays(p, desc), off);
}

/* Adds scale a a^T of a stencil over the full net to the band (NULL: only measures);
 * entries outside the free net are the zero rings and drop out. Returns the stencil's
 * squared norm over the free entries, its share of tr(S). */
static fsp_real stencil(fsp_real *band, int bw, int rows, int cols, const int (*ij)[2],
                        const fsp_real *a, int n, fsp_real scale)
{
    int p, q, idx[4];
    fsp_real tr = 0.0;
    for (p = 0; p < n; p++)
        idx[p] = ij[p][0] < 0 || ij[p][0] >= rows || ij[p][1] < 0 || ij[p][1] >= cols
                     ? -1
                     : ij[p][0] * cols + ij[p][1];
    for (p = 0; p < n; p++) {
        if (idx[p] < 0)
            continue;
        tr += a[p] * a[p];
        if (!band)
            continue;
        for (q = 0; q < n; q++)
            if (idx[q] >= 0 && idx[q] <= idx[p])
                band[FSP_BAND_INDEX(idx[p], idx[q], bw)] += scale * a[p] * a[q];
    }
    return tr;
}

/* The thin-plate term of fit.h on the overlay's uniform net: second differences along
 * u and along w centred on every free control point and on the zero ring around them,
 * and the twist of every cell touching the free net, weighted √2 (counted twice). The
 * spacing is uniform, so its power drops out in σ. Adds scale S to the band (band NULL:
 * nothing) and returns tr(S). stiff (NULL: all 1) multiplies the stencils centred on
 * (i, j), i = -1..rows, j = -1..cols, by stiff[(i + 1) (cols + 2) + j + 1]: the fold
 * guard's local stiffening. */
static fsp_real smoothing(fsp_real *band, int bw, int rows, int cols, fsp_real scale,
                          const fsp_real *stiff)
{
    static const fsp_real d2[3] = { 1.0, -2.0, 1.0 };
    const fsp_real r2 = 1.4142135623730951;
    const fsp_real tw[4] = { r2, -r2, -r2, r2 };
    fsp_real tr = 0.0;
    int i, j;
    for (i = -1; i <= rows; i++)
        for (j = -1; j <= cols; j++) {
            const int su[3][2] = { { i - 1, j }, { i, j }, { i + 1, j } };
            const int sw[3][2] = { { i, j - 1 }, { i, j }, { i, j + 1 } };
            const int st[4][2] = { { i, j }, { i, j + 1 }, { i + 1, j }, { i + 1, j + 1 } };
            fsp_real sc = stiff ? scale * stiff[(i + 1) * (cols + 2) + j + 1] : scale;
            if (i >= 0 && i < rows)
                tr += stencil(band, bw, rows, cols, sw, d2, 3, sc);
            if (j >= 0 && j < cols)
                tr += stencil(band, bw, rows, cols, su, d2, 3, sc);
            tr += stencil(band, bw, rows, cols, st, tw, 4, sc);
        }
    return tr;
}

/* Every overlay control point in model space as fsp_mask_eval computes it (resolve_one,
 * not fsp_refine_resolve's shared rows), so that refined_xyz with this `world` gives
 * fsp_mask_eval's values to the bit with one frame per control point, not up to 16 per
 * overlay at every sample. */
static void resolve_exact(const fsp_mask *m, fsp_real *world)
{
    int k, i, j;
    for (k = 0; k < m->noverlays; k++) {
        const fsp_overlay *o = &m->overlays[k];
        for (i = 0; i < o->rows; i++)
            for (j = 0; j < o->cols; j++)
                resolve_one(m, o, i, j, world + 3 * (o->first + i * o->cols + j));
    }
}

/* The refined surface's x y z at (u, w): fsp_mask_eval's sum, with `world` from
 * resolve_exact for this mask. */
static void refined_xyz(const fsp_mask *m, const fsp_real *world, fsp_real u, fsp_real w,
                        fsp_real p[3])
{
    fsp_surface sf;
    fsp_real pt[FSP_MASK_DIM], off[6][3];
    fsp_mask_surface(m, &sf);
    fsp_surface_eval2(&sf, u, w, pt, NULL, NULL, NULL, NULL, NULL);
    if (m->noverlays > 0) {
        fsp_refine_offset(m, world, u, w, off);
        pt[0] += off[0][0];
        pt[1] += off[0][1];
        pt[2] += off[0][2];
    }
    p[0] = pt[0];
    p[1] = pt[1];
    p[2] = pt[2];
}

static int in_rect(const int rect[4], const fsp_real uw[2])
{
    return uw[0] >= (fsp_real)rect[0] && uw[0] <= (fsp_real)rect[1] && uw[1] >= (fsp_real)rect[2] &&
           uw[1] <= (fsp_real)rect[3];
}

/* The free basis functions of overlay plan q at (u, w): their indices into the net and
 * values; returns how many (0 outside the rectangle). */
static int free_basis(const overlay_plan *q, fsp_real u, fsp_real w, int idx[16], fsp_real val[16])
{
    fsp_real h = 1.0 / (fsp_real)(1 << q->level), bu[3][4], bv[3][4];
    int su, sw, a, b, nb = 0;
    if (!uniform_basis((fsp_real)q->rect[0], h, q->rows + 3, u, &su, bu) ||
        !uniform_basis((fsp_real)q->rect[2], h, q->cols + 3, w, &sw, bv))
        return 0;
    for (a = 0; a < 4; a++) {
        int i = su - 3 + a;
        if (i < 0 || i >= q->rows)
            continue;
        for (b = 0; b < 4; b++) {
            int j = sw - 3 + b;
            if (j < 0 || j >= q->cols)
                continue;
            idx[nb] = i * q->cols + j;
            val[nb++] = bu[0][a] * bv[0][b];
        }
    }
    return nb;
}

typedef struct fit_work {
    fsp_real *band, *rhs, (*uw)[2], (*res)[3], *wt, *tmp, *world, *stiff;
    unsigned char *hit;
} fit_work;

/* Sample s takes part in overlay q's fit: valid, its parameters in the rectangle and
 * outside every trim. */
static int fit_sample(const overlay_plan *q, const fsp_mask *m, const fsp_scan *scan,
                      const fit_work *wk, int s)
{
    return scan->valid[s] && in_rect(q->rect, wk->uw[s]) &&
           fsp_mask_trim_at(m, wk->uw[s][0], wk->uw[s][1]) < 0;
}

/* Overlay o's model-space control points D (n x 3) as offsets in the frames at their
 * Greville points. */
static void store_offsets(fsp_mask *m, const fsp_overlay *o, const fsp_real *D)
{
    int i, j, e;
    for (i = 0; i < o->rows; i++)
        for (j = 0; j < o->cols; j++) {
            fsp_real gu, gw, f[3][3], *dst = m->ocp[o->first + i * o->cols + j];
            const fsp_real *dw = D + (i * o->cols + j) * 3;
            fsp_refine_greville(o, i, j, &gu, &gw);
            fsp_refine_frame(m, gu, gw, f);
            for (e = 0; e < 3; e++)
                dst[e] = f[e][0] * dw[0] + f[e][1] * dw[1] + f[e][2] * dw[2];
        }
}

/* The refined surface's x y z and partials (d/du, d/dw, d2/du2, d2/dudw, d2/dw2) at
 * (u, w), with the overlays' model-space control points `world`. */
static void refined_eval2(const fsp_mask *m, const fsp_real *world, fsp_real u, fsp_real w,
                          int deriv, fsp_real out[6][3])
{
    fsp_surface sf;
    fsp_real b[6][FSP_MASK_DIM], off[6][3];
    int k, c;
    fsp_mask_surface(m, &sf);
    if (deriv)
        fsp_surface_eval2(&sf, u, w, b[0], b[1], b[2], b[3], b[4], b[5]);
    else
        fsp_surface_eval2(&sf, u, w, b[0], NULL, NULL, NULL, NULL, NULL);
    fsp_refine_offset(m, world, u, w, off);
    for (k = 0; k < (deriv ? 6 : 1); k++)
        for (c = 0; c < 3; c++)
            out[k][c] = b[k][c] + off[k][c];
}

/* The closest point of the refined surface to p by damped Newton from (*u, *w), as
 * fsp_fit_project does it on the base; updates (*u, *w). */
typedef struct refined_ctx {
    const fsp_mask *m;
    const fsp_real *world;
} refined_ctx;

static void refined_eval_cb(const void *ctx, fsp_real u, fsp_real w, int second, fsp_real s[6][3])
{
    const refined_ctx *c = ctx;
    refined_eval2(c->m, c->world, u, w, second, s);
}

static void project_refined(const fsp_mask *m, const fsp_real *world, const fsp_real p[3],
                            fsp_real *u, fsp_real *w)
{
    refined_ctx c;
    c.m = m;
    c.world = world;
    (void)fspi_closest_newton(refined_eval_cb, &c, p, FSP_MASK_UMAX, FSP_MASK_WMAX, u, w);
}

/* Solves for the model-space control points D (in wk->rhs) of overlay q from the residuals
 * and weights of the samples listed as wt > 0, with the feature holds and the thin-plate
 * term. */
static fsp_result solve_overlay(const overlay_plan *q, const fit_work *wk, int ns,
                                fsp_real lambda, fsp_diag *diag)
{
    int n = q->rows * q->cols, bw = 3 * q->cols + 3, s, a, b, c, f;
    fsp_real trc = 0.0, wsum = 0.0;
    memset(wk->band, 0, (size_t)n * (size_t)(bw + 1) * sizeof(fsp_real));
    memset(wk->rhs, 0, (size_t)n * 3 * sizeof(fsp_real));
    for (s = 0; s < ns; s++) {
        int idx[16], nb;
        fsp_real val[16];
        if (!(wk->wt[s] > 0.0))
            continue;
        nb = free_basis(q, wk->uw[s][0], wk->uw[s][1], idx, val);
        for (a = 0; a < nb; a++) {
            fsp_real wa = wk->wt[s] * val[a];
            for (b = 0; b < nb; b++)
                if (idx[b] <= idx[a])
                    wk->band[FSP_BAND_INDEX(idx[a], idx[b], bw)] += wa * val[b];
            trc += wa * val[a];
            for (c = 0; c < 3; c++)
                wk->rhs[idx[a] * 3 + c] += wa * wk->res[s][c];
        }
        wsum += wk->wt[s];
    }
    /* The holds: the overlay adds nothing at the characteristic control points' Greville
     * values, so the features land where the base put them. */
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        int r, cc, idx[16], nb;
        fsp_real val[16], hw = FSP_REFINE_HOLD_WEIGHT * wsum / (fsp_real)n;
        fsp_feature_cp((fsp_feature)f, &r, &cc);
        nb = free_basis(q, (fsp_real)(r - 1), (fsp_real)(cc - 1), idx, val);
        for (a = 0; a < nb; a++)
            for (b = 0; b < nb; b++)
                if (idx[b] <= idx[a])
                    wk->band[FSP_BAND_INDEX(idx[a], idx[b], bw)] += hw * val[a] * val[b];
    }
    if (lambda > 0.0) {
        fsp_real trs = smoothing(NULL, bw, q->rows, q->cols, 0.0, NULL);
        smoothing(wk->band, bw, q->rows, q->cols, lambda * trc / trs, wk->stiff);
    }
    return fsp_solve_cholesky_banded(wk->band, n, bw, wk->rhs, 3, 0.0, NULL, diag);
}

/* |residual| of sample s after overlay q with model-space control points D = wk->rhs. */
static fsp_real residual_after(const overlay_plan *q, const fit_work *wk, int s)
{
    int idx[16], nb, a, c;
    fsp_real val[16], e[3];
    nb = free_basis(q, wk->uw[s][0], wk->uw[s][1], idx, val);
    for (c = 0; c < 3; c++) {
        e[c] = wk->res[s][c];
        for (a = 0; a < nb; a++)
            e[c] -= val[a] * wk->rhs[idx[a] * 3 + c];
    }
    return sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
}

/* The unit normals of the refined surface (world: fsp_refine_resolve's), nr, and of the
 * base, nb, at (u, w); 0 where either surface's partials are parallel. */
static int normals(const fsp_mask *m, const fsp_real *world, fsp_real u, fsp_real w,
                   fsp_real nr[3], fsp_real nb[3])
{
    fsp_surface sf;
    fsp_real b[3][FSP_MASK_DIM], off[6][3], ru[3], rw[3], lr, lb;
    int c;
    fsp_mask_surface(m, &sf);
    fsp_surface_eval(&sf, u, w, b[0], b[1], b[2]);
    fsp_refine_offset(m, world, u, w, off);
    for (c = 0; c < 3; c++) {
        ru[c] = b[1][c] + off[1][c];
        rw[c] = b[2][c] + off[2][c];
    }
    fspi_cross3(nr, ru, rw);
    fspi_cross3(nb, b[1], b[2]);
    lr = fspi_norm3(nr);
    lb = fspi_norm3(nb);
    if (!(lr > 0.0) || !(lb > 0.0))
        return 0;
    for (c = 0; c < 3; c++) {
        nr[c] /= lr;
        nb[c] /= lb;
    }
    return 1;
}

/* Where the refined surface folds and the base does not, over overlay q's rectangle
 * outside the trims: on the lattice of FSP_REFINE_FOLD_STEPS points a knot span, a pair
 * of neighbours (in u or in w) whose refined normals turn by more than
 * FSP_REFINE_FOLD_TURN degrees while the base's turn by at most that. A smooth surface
 * turns a few degrees between such neighbours; across a fold, where the surface doubles
 * back, close to 180. Marks in hit (as stiff is indexed, see smoothing) the stencil
 * centres whose stencils reach a control point whose support holds such a pair, and
 * returns how many pairs there are. */
static int folds(const overlay_plan *q, const fsp_mask *m, const fsp_real *world, unsigned char *hit)
{
    enum { STEPS = FSP_REFINE_FOLD_STEPS, MAXW = 13 * FSP_REFINE_FOLD_STEPS + 1 };
    static const fsp_real deg = 3.14159265358979323846 / 180.0;
    fsp_real nr[2][MAXW][3], nb[2][MAXW][3], lim = cos(FSP_REFINE_FOLD_TURN * deg);
    fsp_real h = 1.0 / (fsp_real)(1 << q->level);
    unsigned char ok[2][MAXW];
    const int *rect = q->rect;
    int nu = (rect[1] - rect[0]) * STEPS, nw = (rect[3] - rect[2]) * STEPS, i, j, n = 0;
    memset(hit, 0, (size_t)((q->rows + 2) * (q->cols + 2)));
    for (i = 0; i <= nu; i++) {
        int cur = i & 1, prev = cur ^ 1;
        fsp_real u = (fsp_real)rect[0] + (fsp_real)i / STEPS;
        for (j = 0; j <= nw; j++) {
            fsp_real w = (fsp_real)rect[2] + (fsp_real)j / STEPS;
            int a, b, su, sw;
            ok[cur][j] = fsp_mask_trim_at(m, u, w) < 0 && normals(m, world, u, w, nr[cur][j], nb[cur][j]);
            if (!ok[cur][j])
                continue;
            if (!(j > 0 && ok[cur][j - 1] && fspi_dot3(nr[cur][j], nr[cur][j - 1]) < lim &&
                  fspi_dot3(nb[cur][j], nb[cur][j - 1]) >= lim) &&
                !(i > 0 && ok[prev][j] && fspi_dot3(nr[cur][j], nr[prev][j]) < lim &&
                  fspi_dot3(nb[cur][j], nb[prev][j]) >= lim))
                continue;
            n++;
            /* the free control points over (u, w) are su - 3 .. su (likewise along w); the
             * stencils touching them are centred one further out */
            su = (int)floor(((fsp_real)i / STEPS) / h);
            sw = (int)floor(((fsp_real)j / STEPS) / h);
            for (a = su - 4; a <= su + 1; a++)
                for (b = sw - 4; b <= sw + 1; b++)
                    if (a >= -1 && a <= q->rows && b >= -1 && b <= q->cols)
                        hit[(a + 1) * (q->cols + 2) + b + 1] = 1;
        }
    }
    return n;
}

/* Overlay q's solve with `rounds` of robust reweighting from unit weights on the samples
 * that take part (wk->res holds their residuals); the control points in wk->rhs. */
static fsp_result solve_robust(const overlay_plan *q, const fsp_mask *m, const fsp_scan *scan,
                               const fit_work *wk, int ns, fsp_real lambda, int rounds,
                               fsp_real size, fsp_diag *diag)
{
    fsp_result r;
    int s, round;
    for (s = 0; s < ns; s++) /* -1: not in this fit; the rounds below skip it by this mark */
        wk->wt[s] = fit_sample(q, m, scan, wk, s) ? 1.0 : -1.0;
    for (round = 0;; round++) {
        fsp_real scale;
        int nt = 0;
        if ((r = solve_overlay(q, wk, ns, lambda, diag)) != FSP_OK)
            return fspi_diag_fail(diag, r, 0, "overlay",
                                  "overlay '%s' level %d: the samples do not fix its control points",
                                  q->name, q->level);
        if (round == rounds)
            return FSP_OK;
        /* Tukey's biweight on the residuals after this solve, scaled by their median
         * absolute value: the samples that no smooth offset reaches (a lid's edge
         * against the eyeball, the lashes, the lips' inner rim) stop pulling. */
        for (s = 0; s < ns; s++)
            if (!(wk->wt[s] < 0.0))
                wk->tmp[nt++] = residual_after(q, wk, s);
        scale = FSP_REFINE_ROBUST_C * 1.4826 * fspi_select_kth(wk->tmp, nt, nt / 2);
        if (!(scale > 1e-10 * size))
            return FSP_OK; /* the data are fitted to rounding already: nothing to weigh */
        for (s = 0; s < ns; s++) {
            fsp_real e, t;
            if (wk->wt[s] < 0.0)
                continue;
            e = residual_after(q, wk, s);
            t = e / scale;
            wk->wt[s] = t < 1.0 ? (1.0 - t * t) * (1.0 - t * t) : 0.0;
        }
    }
}

/* The sum of squared distances from overlay q's samples (fit_sample) to the surface of m
 * at their parameters wk->uw (wk->world: resolve_exact's for m); *cnt: how many. */
static fsp_real fit_sse(const overlay_plan *q, const fsp_mask *m, const fsp_scan *scan, const fit_work *wk,
                        int ns, int *cnt)
{
    fsp_real sse = 0.0;
    int s;
    *cnt = 0;
    for (s = 0; s < ns; s++) {
        fsp_real sp[3], e0, e1, e2;
        if (!fit_sample(q, m, scan, wk, s))
            continue;
        refined_xyz(m, wk->world, wk->uw[s][0], wk->uw[s][1], sp);
        e0 = scan->xyz[s][0] - sp[0];
        e1 = scan->xyz[s][1] - sp[1];
        e2 = scan->xyz[s][2] - sp[2];
        sse += e0 * e0 + e1 * e1 + e2 * e2;
        ++*cnt;
    }
    return sse;
}

/* The sum of squared distances from the valid samples whose given parameters uw lie in
 * rect (the trims' too: a fit's rms_closest counts them, and the overlays move the surface
 * over the holes as well) to the surface of m, each the smaller of the distance at uw and
 * that to its closest point (world: fsp_refine_resolve's for m), as a fit's rms_closest
 * measures them; n: how many. The closest point's search starts from `from`, the
 * refinement's last parameters of each sample (its closest points on the refined surface
 * as the last correction left them): a few Newton steps from there, where the given
 * parameters lag the skin by up to half a knot span. Every FSP_REFINE_GUARD_EVERY-th of
 * those samples in grid order is measured: the rms is a guard's estimate, not a report's. */
static fsp_real closest_sse(const int rect[4], const fsp_mask *m, const fsp_real *world,
                            const fsp_scan *scan, const fsp_real (*uw)[2], const fsp_real (*from)[2],
                            int ns, int *n)
{
    fsp_real sse = 0.0;
    int s, seen = 0;
    *n = 0;
    for (s = 0; s < ns; s++) {
        fsp_real u = uw[s][0], w = uw[s][1], sp[6][3], e[3], d, dc;
        int c;
        if (!scan->valid[s] || !in_rect(rect, uw[s]) || seen++ % FSP_REFINE_GUARD_EVERY)
            continue;
        refined_eval2(m, world, u, w, 0, sp);
        for (c = 0; c < 3; c++)
            e[c] = scan->xyz[s][c] - sp[0][c];
        d = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
        u = from[s][0];
        w = from[s][1];
        project_refined(m, world, scan->xyz[s], &u, &w);
        refined_eval2(m, world, u, w, 0, sp);
        for (c = 0; c < 3; c++)
            e[c] = scan->xyz[s][c] - sp[0][c];
        dc = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
        sse += dc < d ? dc * dc : d * d;
        ++*n;
    }
    return sse;
}

/* The closest-point guard of region `name` (its overlays at every level of m, the
 * samples of its level-1 rectangle): the rms distance of closest_sse with them and with
 * their offsets zero into rep's overlays of that name; when with them is larger than
 * FSP_REFINE_WORSE times without (and by more than rounding, 1e-10 size), their offsets
 * stay zero and the reports say so
 * (`worse`). `save` holds the region's offsets meanwhile (3 reals a control point: the
 * band, spent, holds at least 3 cols + 4 reals for each control point of the region's
 * largest overlay, and a region has one overlay a level); `world` is scratch. Returns 1 when it left the region out. */
static int guard_region(const char *name, fsp_mask *m, fsp_real *world, fsp_real *save,
                        const fsp_scan *scan, const fsp_params *params, const fsp_real (*from)[2],
                        fsp_real size, fsp_refine_report *rep)
{
    fsp_real with, without;
    int rect[4], k, n, worse, used = 0;
    if (!fsp_refine_region_rect(name, 1, rect))
        return 0;
    fsp_refine_resolve(m, world);
    with = closest_sse(rect, m, world, scan, (const fsp_real(*)[2])params->uw, from, scan->rows * scan->cols, &n);
    for (k = 0; k < m->noverlays; k++) {
        const fsp_overlay *o = &m->overlays[k];
        size_t bytes = sizeof m->ocp[0] * (size_t)(o->rows * o->cols);
        if (strcmp(o->name, name))
            continue;
        memcpy(save + 3 * used, m->ocp[o->first], bytes);
        memset(m->ocp[o->first], 0, bytes);
        used += o->rows * o->cols;
    }
    fsp_refine_resolve(m, world);
    without = closest_sse(rect, m, world, scan, (const fsp_real(*)[2])params->uw, from, scan->rows * scan->cols, &n);
    with = n ? sqrt(with / (fsp_real)n) : 0.0;
    without = n ? sqrt(without / (fsp_real)n) : 0.0;
    worse = with > FSP_REFINE_WORSE * without + 1e-10 * size;
    used = 0;
    for (k = 0; k < m->noverlays; k++) {
        const fsp_overlay *o = &m->overlays[k];
        if (strcmp(o->name, name))
            continue;
        if (!worse)
            memcpy(m->ocp[o->first], save + 3 * used, sizeof m->ocp[0] * (size_t)(o->rows * o->cols));
        used += o->rows * o->cols;
        rep->overlay[k].closest_with = with;
        rep->overlay[k].closest_without = without;
        rep->overlay[k].worse = worse;
    }
    return worse;
}

fsp_result fsp_refine_fit(fsp_mask *mask, const fsp_scan *scan, const fsp_params *params,
                          const fsp_refine_desc *desc, void *work, size_t work_size,
                          fsp_refine_report *report, fsp_diag *diag)
{
    overlay_plan p[FSP_REFINE_MAX];
    fsp_refine_desc d;
    fsp_refine_report rep;
    fsp_mask m;
    fsp_result r;
    size_t need, off[9];
    fit_work wk;
    fsp_real lambda, size;
    int np, k, s, ns = scan->rows * scan->cols, rounds, corrections, guard, compare;
    unsigned char *base = work;

    memset(&d, 0, sizeof d);
    if (desc)
        d = *desc;
    if ((r = check_desc(&d, diag)) != FSP_OK)
        return r;
    if (params->rows != scan->rows || params->cols != scan->cols)
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "params",
                              "parameters for %d x %d samples, scan of %d x %d", params->rows,
                              params->cols, scan->rows, scan->cols);
    np = plan_overlays(p, &d);
    need = layout(scan, p, np, off);
    if (work_size < need || ((uintptr_t)work & 7u))
        return fspi_diag_fail(diag, FSP_E_BUFFER, 0, "work",
                              "work memory of %zu bytes, %zu needed (8-byte aligned)", work_size, need);
    lambda = d.smooth == 0.0 ? FSP_REFINE_SMOOTH_DEFAULT : d.smooth;
    rounds = d.robust < 0 ? 0 : d.robust == 0 ? FSP_REFINE_ROBUST_ROUNDS : d.robust;
    guard = d.unfold >= 0;
    compare = !d.keep_worse;
    corrections = d.keep_params || d.corrections < 0 ? 0
                  : d.corrections == 0 ? FSP_REFINE_CORRECTIONS : d.corrections;
    wk.band = (fsp_real *)(base + off[0]);
    wk.rhs = (fsp_real *)(base + off[1]);
    wk.uw = (fsp_real(*)[2])(base + off[2]);
    wk.res = (fsp_real(*)[3])(base + off[3]);
    wk.wt = (fsp_real *)(base + off[4]);
    wk.tmp = (fsp_real *)(base + off[5]);
    wk.world = (fsp_real *)(base + off[6]);
    wk.stiff = (fsp_real *)(base + off[7]);
    wk.hit = base + off[8];

    m = *mask;
    fsp_refine_clear(&m);
    memset(&rep, 0, sizeof rep);
    {   /* the size of the base net, for telling rounding from residuals */
        fsp_real lo[3] = { INFINITY, INFINITY, INFINITY }, hi[3] = { -INFINITY, -INFINITY, -INFINITY };
        int rr, cc, e;
        for (rr = 0; rr < FSP_MASK_ROWS; rr++)
            for (cc = 0; cc < FSP_MASK_COLS; cc++)
                for (e = 0; e < 3; e++) {
                    lo[e] = fmin(lo[e], m.cp[rr][cc][e]);
                    hi[e] = fmax(hi[e], m.cp[rr][cc][e]);
                }
        size = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                    (hi[2] - lo[2]) * (hi[2] - lo[2]));
    }

    /* The samples' first parameters are the given ones, not their closest points on the
     * base: where the base lies about as far from the skin as its own radius of curvature
     * (the nasion's valley, ~0.5 cm behind the skin and as tightly curved on ICT heads)
     * the closest point jumps between the valley's sides from one sample to the next, and
     * an overlay fitted at such parameters folds. The corrections below project onto the
     * refined surface, which lies close to the skin. */
    for (s = 0; s < ns; s++) {
        wk.uw[s][0] = params->uw[s][0];
        wk.uw[s][1] = params->uw[s][1];
    }

    for (k = 0; k < np; k++) {
        const overlay_plan *q = &p[k];
        fsp_overlay *o;
        int cnt = 0, corr, stiffer = 0, dropped;
        fsp_real sse = 0.0, sse2 = 0.0, lam;
        fsp_refine_overlay_report *orep = &rep.overlay[k];
        if ((r = fsp_refine_add(&m, q->name, q->level, q->rect, diag)) != FSP_OK)
            return r;
        o = &m.overlays[m.noverlays - 1];
        for (corr = 0;; corr++) {
            lam = lambda;
            for (s = 0; s < (q->rows + 2) * (q->cols + 2); s++)
                wk.stiff[s] = 1.0;
            /* The residuals from the surface so far (this overlay's offsets zero). */
            memset(m.ocp[o->first], 0, sizeof m.ocp[0] * (size_t)(q->rows * q->cols));
            cnt = 0;
            sse = 0.0;
            resolve_exact(&m, wk.world);
            for (s = 0; s < ns; s++) {
                fsp_real sp[3];
                int c;
                wk.wt[s] = -1.0; /* not in this fit: the rounds below skip it by this mark */
                if (!fit_sample(q, &m, scan, &wk, s))
                    continue;
                refined_xyz(&m, wk.world, wk.uw[s][0], wk.uw[s][1], sp);
                for (c = 0; c < 3; c++)
                    wk.res[s][c] = scan->xyz[s][c] - sp[c];
                sse += wk.res[s][0] * wk.res[s][0] + wk.res[s][1] * wk.res[s][1] + wk.res[s][2] * wk.res[s][2];
                wk.wt[s] = 1.0;
                cnt++;
            }
            if (cnt == 0)
                return fspi_diag_fail(diag, FSP_E_TOO_FEW_POINTS, 0, "overlay",
                                      "overlay '%s' level %d: no samples in u [%d, %d] w [%d, %d] outside the trims",
                                      q->name, q->level, q->rect[0], q->rect[1], q->rect[2], q->rect[3]);
            orep->rms_before = sqrt(sse / (fsp_real)cnt); /* at the last parameters */
            /* A fold where the base has none: the residuals ask for more than a smooth
             * overlay that vanishes at its border can give without doubling back (a
             * tangential part, where the given parameters lag the skin up to the
             * border). The smoothness term is made stiffer where the surface folds, until
             * it does not, so that the correction below projects onto a surface without
             * the fold; the overlay is left out when even the stiffest folds. Each solve
             * after a correction, at parameters whose residuals lie along the normals,
             * starts from the plain term again. */
            for (dropped = 0;;) {
                int c, nst = (q->rows + 2) * (q->cols + 2);
                if ((r = solve_robust(q, &m, scan, &wk, ns, lam, rounds, size, diag)) != FSP_OK)
                    return r;
                store_offsets(&m, o, wk.rhs);
                fsp_refine_resolve(&m, wk.world);
                if (!guard || !folds(q, &m, wk.world, wk.hit))
                    break;
                if (stiffer == FSP_REFINE_FOLD_STIFFEN_MAX) {
                    dropped = 1;
                    memset(m.ocp[o->first], 0, sizeof m.ocp[0] * (size_t)(q->rows * q->cols));
                    fsp_refine_resolve(&m, wk.world);
                    break;
                }
                if (!(lam > 0.0))
                    lam = FSP_REFINE_SMOOTH_DEFAULT; /* no term asked for: the default's */
                for (c = 0; c < nst; c++)
                    if (wk.hit[c])
                        wk.stiff[c] *= FSP_REFINE_FOLD_STIFFEN;
                stiffer++;
            }
            if (corr == corrections)
                break;
            /* Parameter correction: each sample of the rectangle to its closest point on
             * the refined surface, this overlay included. */
            for (s = 0; s < ns; s++)
                if (scan->valid[s] && in_rect(q->rect, wk.uw[s]))
                    project_refined(&m, wk.world, scan->xyz[s], &wk.uw[s][0], &wk.uw[s][1]);
        }
        resolve_exact(&m, wk.world);
        sse2 = fit_sse(q, &m, scan, &wk, ns, &cnt);
        strcpy(orep->name, q->name);
        orep->level = q->level;
        orep->cps = q->rows * q->cols;
        orep->samples = cnt;
        orep->rms_after = cnt ? sqrt(sse2 / (fsp_real)cnt) : 0.0;
        orep->stiffened = stiffer;
        orep->dropped = dropped;
        rep.noverlays = k + 1;
    }
    /* The closest-point guard, region by region, once all its levels are fitted: a region
     * whose overlays leave its samples farther from the surface than the surface without
     * them (a fit's rms_closest, from the given parameters) is left out. The figures of a
     * region left out are then those of the surface without it. */
    if (compare) {
        static const char *const names[2] = { "mouth", "eyes" };
        int left = 0;
        for (k = 0; k < 2; k++)
            if (d.regions & (1 << k))
                left |= guard_region(names[k], &m, wk.world, wk.band, scan, params,
                                     (const fsp_real(*)[2])wk.uw, size, &rep);
        if (left) {
            resolve_exact(&m, wk.world);
            for (k = 0; k < rep.noverlays; k++) {
                fsp_real sse2;
                int cnt;
                if (!rep.overlay[k].worse)
                    continue;
                sse2 = fit_sse(&p[k], &m, scan, &wk, ns, &cnt);
                rep.overlay[k].rms_before = rep.overlay[k].rms_after = cnt ? sqrt(sse2 / (fsp_real)cnt) : 0.0;
            }
        }
    }
    *mask = m;
    if (report)
        *report = rep;
    return FSP_OK;
}
