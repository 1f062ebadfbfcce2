/* src/param.c — parameter assignment: equidistant, chord length, pinned. */
#include <assert.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "facespline/param.h"
#include "text_int.h"

static const char *const kind_names[] = { "equidistant", "chord", "pinned", "registered" };

const char *fsp_param_kind_name(fsp_param_kind kind)
{
    if ((int)kind < 0 || (int)kind > 3)
        return NULL;
    return kind_names[kind];
}

fsp_result fsp_param_kind_parse(const char *name, fsp_param_kind *kind)
{
    int k;
    for (k = 0; k < 4; k++)
        if (!strcmp(name, kind_names[k])) {
            *kind = (fsp_param_kind)k;
            return FSP_OK;
        }
    return FSP_E_UNKNOWN_NAME;
}

#define PARAMS_ALIGN 16

size_t fsp_params_bytes(int rows, int cols)
{
    if (rows < 1 || rows > FSP_SCAN_MAX_ROWS || cols < 1 || cols > FSP_SCAN_MAX_COLS)
        return 0;
    return sizeof(fsp_real) * (2 * (size_t)rows * (size_t)cols + (size_t)rows + (size_t)cols) +
           PARAMS_ALIGN - 1;
}

fsp_result fsp_params_init(fsp_params *p, int rows, int cols, void *mem, size_t mem_size)
{
    size_t need = fsp_params_bytes(rows, cols);
    unsigned char *m = mem;
    assert(p);
    if (need == 0)
        return FSP_E_RANGE;
    if (!mem || mem_size < need)
        return FSP_E_BUFFER;
    m += (PARAMS_ALIGN - (size_t)((uintptr_t)m % PARAMS_ALIGN)) % PARAMS_ALIGN;
    p->uw = (fsp_real(*)[2])(void *)m;
    p->u_row = (fsp_real *)(void *)(m + sizeof(fsp_real[2]) * (size_t)rows * (size_t)cols);
    p->w_col = p->u_row + rows;
    p->max_rows = rows;
    p->max_cols = cols;
    p->rows = 0;
    p->cols = 0;
    p->kind = FSP_PARAM_EQUIDISTANT;
    p->separable = 1;
    return FSP_OK;
}

/* FSP_E_RANGE for a grid too small to parameterise, FSP_E_BUFFER for one larger than
 * the parameters' memory. */
static fsp_result check_fits(const fsp_params *p, const fsp_scan *scan)
{
    if (scan->rows < 2 || scan->cols < 2)
        return FSP_E_RANGE;
    if (scan->rows > p->max_rows || scan->cols > p->max_cols)
        return FSP_E_BUFFER;
    return FSP_OK;
}

/* Fills uw from u_row and w_col. */
static void fill_separable(fsp_params *p)
{
    int g, h;
    for (g = 0; g < p->rows; g++)
        for (h = 0; h < p->cols; h++) {
            p->uw[g * p->cols + h][0] = p->u_row[g];
            p->uw[g * p->cols + h][1] = p->w_col[h];
        }
}

fsp_result fsp_param_equidistant(fsp_params *p, const fsp_scan *scan)
{
    int g, h;
    fsp_result r;
    assert(p && scan);
    if ((r = check_fits(p, scan)) != FSP_OK)
        return r;
    p->rows = scan->rows;
    p->cols = scan->cols;
    p->kind = FSP_PARAM_EQUIDISTANT;
    p->separable = 1;
    for (g = 0; g < p->rows; g++)
        p->u_row[g] = FSP_MASK_UMAX * (fsp_real)g / (fsp_real)(p->rows - 1);
    for (h = 0; h < p->cols; h++)
        p->w_col[h] = FSP_MASK_WMAX * (fsp_real)h / (fsp_real)(p->cols - 1);
    p->u_row[p->rows - 1] = FSP_MASK_UMAX;
    p->w_col[p->cols - 1] = FSP_MASK_WMAX;
    fill_separable(p);
    return FSP_OK;
}

/* Average normalised chord-length steps over the lines of the grid along one direction.
 * A line is a grid column (along = rows) or row (along = cols). A missing step (either
 * end invalid) takes the mean of the line's valid steps. Writes n values from 0 to top. */
static fsp_result chord_axis(fsp_real *out, const fsp_scan *scan, int by_rows, fsp_real top)
{
    int n = by_rows ? scan->rows : scan->cols, lines = by_rows ? scan->cols : scan->rows;
    int line, k, votes = 0;
    fsp_real acc[FSP_SCAN_MAX_ROWS > FSP_SCAN_MAX_COLS ? FSP_SCAN_MAX_ROWS : FSP_SCAN_MAX_COLS];
    fsp_real step[FSP_SCAN_MAX_ROWS > FSP_SCAN_MAX_COLS ? FSP_SCAN_MAX_ROWS : FSP_SCAN_MAX_COLS];
    for (k = 0; k < n; k++)
        acc[k] = 0.0;
    for (line = 0; line < lines; line++) {
        fsp_real sum = 0.0, total = 0.0, mean;
        int good = 0;
        for (k = 1; k < n; k++) {
            int a = by_rows ? (k - 1) * scan->cols + line : line * scan->cols + k - 1;
            int b = by_rows ? k * scan->cols + line : line * scan->cols + k;
            if (scan->valid[a] && scan->valid[b]) {
                fsp_real dx = scan->xyz[b][0] - scan->xyz[a][0];
                fsp_real dy = scan->xyz[b][1] - scan->xyz[a][1];
                fsp_real dz = scan->xyz[b][2] - scan->xyz[a][2];
                step[k] = sqrt(dx * dx + dy * dy + dz * dz);
                sum += step[k];
                good++;
            } else {
                step[k] = -1.0;
            }
        }
        if (good == 0 || !(sum > 0.0))
            continue;
        mean = sum / good;
        for (k = 1; k < n; k++) {
            if (step[k] < 0.0)
                step[k] = mean;
            total += step[k];
        }
        for (k = 1; k < n; k++)
            acc[k] += step[k] / total;
        votes++;
    }
    if (votes == 0)
        return FSP_E_DEGENERATE;
    out[0] = 0.0;
    for (k = 1; k < n; k++) {
        if (!(acc[k] > 0.0))
            return FSP_E_DEGENERATE;
        out[k] = out[k - 1] + acc[k] / votes;
    }
    for (k = 1; k < n; k++)
        out[k] = top * out[k] / out[n - 1];
    out[n - 1] = top;
    return FSP_OK;
}

fsp_result fsp_param_chord(fsp_params *p, const fsp_scan *scan)
{
    fsp_result r;
    fsp_real u[FSP_SCAN_MAX_ROWS], w[FSP_SCAN_MAX_COLS];
    assert(p && scan);
    if ((r = check_fits(p, scan)) != FSP_OK)
        return r;
    r = chord_axis(u, scan, 1, FSP_MASK_UMAX);
    if (r != FSP_OK)
        return r;
    r = chord_axis(w, scan, 0, FSP_MASK_WMAX);
    if (r != FSP_OK)
        return r;
    memcpy(p->u_row, u, sizeof u[0] * (size_t)scan->rows);
    memcpy(p->w_col, w, sizeof w[0] * (size_t)scan->cols);
    p->rows = scan->rows;
    p->cols = scan->cols;
    p->kind = FSP_PARAM_CHORD;
    p->separable = 1;
    fill_separable(p);
    return FSP_OK;
}

/* Monotone cubic (Fritsch–Carlson, as in PCHIP) through 4 points with increasing x and
 * y, evaluated at t (clamped to [x0, x3]). */
static fsp_real pchip4(const fsp_real x[4], const fsp_real y[4], fsp_real t)
{
    fsp_real hk[3], d[3], m[4], s, h, a, b;
    int k;
    for (k = 0; k < 3; k++) {
        hk[k] = x[k + 1] - x[k];
        d[k] = (y[k + 1] - y[k]) / hk[k];
    }
    for (k = 1; k < 3; k++) {
        fsp_real w1 = 2 * hk[k] + hk[k - 1], w2 = hk[k] + 2 * hk[k - 1];
        m[k] = (w1 + w2) / (w1 / d[k - 1] + w2 / d[k]);
    }
    m[0] = ((2 * hk[0] + hk[1]) * d[0] - hk[0] * d[1]) / (hk[0] + hk[1]);
    if (m[0] < 0)
        m[0] = 0;
    else if (m[0] > 3 * d[0])
        m[0] = 3 * d[0];
    m[3] = ((2 * hk[2] + hk[1]) * d[2] - hk[2] * d[1]) / (hk[2] + hk[1]);
    if (m[3] < 0)
        m[3] = 0;
    else if (m[3] > 3 * d[2])
        m[3] = 3 * d[2];
    if (t <= x[0])
        return y[0];
    if (t >= x[3])
        return y[3];
    k = t < x[1] ? 0 : t < x[2] ? 1 : 2;
    h = hk[k];
    s = (t - x[k]) / h;
    a = s * s * (3 - 2 * s);
    b = s * s * (s - 1);
    /* Hermite form: y0 (1 - a) + y1 a + h (m0 (s - 2 s² + s³) + m1 (s³ - s²)). */
    return y[k] * (1 - a) + y[k + 1] * a + h * (m[k] * (s - 2 * s * s + s * s * s) + m[k + 1] * b);
}

static fsp_real smoothstep01(fsp_real t)
{
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    return t * t * (3 - 2 * t);
}

/* Blend between value a at position pa and value b at position pb (pa != pb). */
static fsp_real blend(fsp_real a, fsp_real pa, fsp_real b, fsp_real pb, fsp_real at)
{
    return a + (b - a) * smoothstep01((at - pa) / (pb - pa));
}

fsp_result fsp_param_pinned(fsp_params *p, const fsp_scan *scan, const fsp_landmarks *lm,
                            fsp_diag *diag)
{
    const fsp_real *rw = lm->row, *cl = lm->col;
    fsp_real ut[4] = { 0, 4, 7, FSP_MASK_UMAX }, wt[4] = { 0, 5, 8, FSP_MASK_WMAX };
    fsp_result r;
    int g, h;
    assert(p && scan && lm);
    if ((r = check_fits(p, scan)) != FSP_OK)
        return r;
    r = fsp_landmarks_check(lm, scan->rows, scan->cols, diag);
    if (r != FSP_OK)
        return r;
    p->rows = scan->rows;
    p->cols = scan->cols;
    p->kind = FSP_PARAM_PINNED;
    for (g = 0; g < p->rows; g++) {
        fsp_real x[4];
        x[0] = 0;
        x[1] = blend(cl[FSP_RIGHT_EYE], rw[FSP_RIGHT_EYE], cl[FSP_RIGHT_MOUTH], rw[FSP_RIGHT_MOUTH], g);
        x[2] = blend(cl[FSP_LEFT_EYE], rw[FSP_LEFT_EYE], cl[FSP_LEFT_MOUTH], rw[FSP_LEFT_MOUTH], g);
        x[3] = (fsp_real)(p->cols - 1);
        for (h = 0; h < p->cols; h++)
            p->uw[g * p->cols + h][1] = pchip4(x, wt, (fsp_real)h);
    }
    for (h = 0; h < p->cols; h++) {
        fsp_real x[4];
        x[0] = 0;
        x[1] = blend(rw[FSP_RIGHT_EYE], cl[FSP_RIGHT_EYE], rw[FSP_LEFT_EYE], cl[FSP_LEFT_EYE], h);
        x[2] = blend(rw[FSP_RIGHT_MOUTH], cl[FSP_RIGHT_MOUTH], rw[FSP_LEFT_MOUTH], cl[FSP_LEFT_MOUTH], h);
        x[3] = (fsp_real)(p->rows - 1);
        for (g = 0; g < p->rows; g++)
            p->uw[g * p->cols + h][0] = pchip4(x, ut, (fsp_real)g);
    }
    p->separable = rw[FSP_RIGHT_EYE] == rw[FSP_LEFT_EYE] && rw[FSP_RIGHT_MOUTH] == rw[FSP_LEFT_MOUTH] &&
                   cl[FSP_RIGHT_EYE] == cl[FSP_RIGHT_MOUTH] && cl[FSP_LEFT_EYE] == cl[FSP_LEFT_MOUTH];
    if (p->separable) {
        for (g = 0; g < p->rows; g++)
            p->u_row[g] = p->uw[g * p->cols][0];
        for (h = 0; h < p->cols; h++)
            p->w_col[h] = p->uw[h][1];
    }
    return FSP_OK;
}
