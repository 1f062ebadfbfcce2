/* src/scan.c — the range grid and its `facespline-grid 1` file format. */
#include <assert.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "facespline/scan.h"
#include "text_int.h"

/* The samples start at the first 16-byte boundary in the caller's memory. */
#define SCAN_ALIGN 16

static size_t sample_bytes(size_t n)
{
    return n * (sizeof(fsp_real[3]) + sizeof(float[3]) + 1);
}

size_t fsp_scan_bytes(int rows, int cols)
{
    if (rows < 1 || rows > FSP_SCAN_MAX_ROWS || cols < 1 || cols > FSP_SCAN_MAX_COLS)
        return 0;
    return sample_bytes((size_t)rows * (size_t)cols) + SCAN_ALIGN - 1;
}

static void clear(fsp_scan *scan, int rows, int cols)
{
    size_t n = (size_t)rows * (size_t)cols;
    scan->rows = rows;
    scan->cols = cols;
    scan->has_color = 0;
    scan->has_cylinder = 0;
    memset(scan->cylinder, 0, sizeof scan->cylinder);
    memset(scan->valid, 0, n);
    memset(scan->xyz, 0, sizeof scan->xyz[0] * n);
    memset(scan->rgb, 0, sizeof scan->rgb[0] * n);
}

fsp_result fsp_scan_init(fsp_scan *scan, int rows, int cols, void *mem, size_t mem_size)
{
    size_t need = fsp_scan_bytes(rows, cols), n, skip;
    unsigned char *m = mem;
    assert(scan);
    if (need == 0)
        return FSP_E_RANGE;
    if (!mem || mem_size < need)
        return FSP_E_BUFFER;
    n = (size_t)rows * (size_t)cols;
    skip = (SCAN_ALIGN - (size_t)((uintptr_t)m % SCAN_ALIGN)) % SCAN_ALIGN;
    m += skip;
    /* Widest element first, so each array stays aligned for its type. */
    scan->xyz = (fsp_real(*)[3])(void *)m;
    scan->rgb = (float(*)[3])(void *)(m + sizeof(fsp_real[3]) * n);
    scan->valid = m + (sizeof(fsp_real[3]) + sizeof(float[3])) * n;
    scan->capacity = (int)n;
    clear(scan, rows, cols);
    return FSP_OK;
}

fsp_result fsp_scan_reset(fsp_scan *scan, int rows, int cols)
{
    assert(scan);
    if (rows < 1 || cols < 1 || rows > FSP_SCAN_MAX_ROWS || cols > FSP_SCAN_MAX_COLS)
        return FSP_E_RANGE;
    if ((long)rows * cols > scan->capacity)
        return FSP_E_BUFFER;
    clear(scan, rows, cols);
    return FSP_OK;
}

fsp_result fsp_scan_copy(fsp_scan *dst, const fsp_scan *src)
{
    size_t n;
    assert(dst && src);
    n = (size_t)src->rows * (size_t)src->cols;
    if (n > (size_t)dst->capacity)
        return FSP_E_BUFFER;
    if (dst == src)
        return FSP_OK;
    dst->rows = src->rows;
    dst->cols = src->cols;
    dst->has_color = src->has_color;
    dst->has_cylinder = src->has_cylinder;
    memcpy(dst->cylinder, src->cylinder, sizeof dst->cylinder);
    memmove(dst->xyz, src->xyz, sizeof dst->xyz[0] * n);
    memmove(dst->rgb, src->rgb, sizeof dst->rgb[0] * n);
    memmove(dst->valid, src->valid, n);
    return FSP_OK;
}

/* One pass over the input; stores into `scan` only when `store` is set, so the first
 * pass validates everything and a failing read leaves the scan untouched. */
static fsp_result parse(fsp_scan *scan, int store, const char *buf, size_t len, fsp_diag *diag,
                        int *size_rows, int *size_cols)
{
    fspi_text t;
    fsp_result r;
    int rows = 0, cols = 0, have_cyl = 0, color = -1, n = 0, i;
    fsp_real cyl[4] = { 0, 0, 0, 0 };

    fspi_text_init(&t, buf, len);
    if ((r = fspi_text_header(&t, "facespline-grid", 1, diag)) != FSP_OK)
        return r;
    /* Header entries: size (required), cylinder (optional), in any order, before data. */
    for (;;) {
        fspi_text save = t;
        if (!fspi_text_next_line(&t)) {
            if (rows)
                return fspi_diag_index(diag, 0, fspi_diag_fail(diag, FSP_E_TRUNCATED, t.line + 1, "sample",
                                     "input ends after 0 of %d samples", rows * cols));
            return fspi_diag_fail(diag, FSP_E_TRUNCATED, t.line + 1, "size",
                                 "input ends before the 'size ROWS COLS' line");
        }
        if (fspi_text_accept(&t, "size")) {
            if (rows)
                return fspi_text_fail(&t, diag, FSP_E_DUPLICATE, "size", "size given twice");
            /* Above the maximum is FSP_E_TOO_LARGE; zero or negative stays FSP_E_RANGE. */
            if ((r = fspi_text_count(&t, 1, FSP_SCAN_MAX_ROWS, &rows, "size", diag)) != FSP_OK ||
                (r = fspi_text_count(&t, 1, FSP_SCAN_MAX_COLS, &cols, "size", diag)) != FSP_OK ||
                (r = fspi_text_line_end(&t, "size", diag)) != FSP_OK)
                return r;
        } else if (fspi_text_accept(&t, "cylinder")) {
            if (have_cyl)
                return fspi_text_fail(&t, diag, FSP_E_DUPLICATE, "cylinder",
                                     "cylinder given twice");
            for (i = 0; i < 4; i++)
                if ((r = fspi_text_real(&t, &cyl[i], "cylinder", diag)) != FSP_OK)
                    return r;
            if ((r = fspi_text_line_end(&t, "cylinder", diag)) != FSP_OK)
                return r;
            have_cyl = 1;
        } else {
            if (!rows)
                return fspi_text_fail(&t, diag, FSP_E_MISSING, "size",
                                     "expected 'size ROWS COLS' before the samples");
            t = save;
            break;
        }
    }
    if (size_rows) {
        *size_rows = rows;
        *size_cols = cols;
        return FSP_OK;
    }
    if ((long)rows * cols > scan->capacity)
        return fspi_diag_fail(diag, FSP_E_BUFFER, 0, "size",
                             "a %d x %d grid does not fit the scan's %d samples", rows, cols,
                             scan->capacity);
    if (store) {
        clear(scan, rows, cols);
        scan->has_cylinder = have_cyl;
        memcpy(scan->cylinder, cyl, sizeof cyl);
    }
    while (fspi_text_next_line(&t)) {
        fsp_real v[6];
        const char *w;
        size_t wn;
        int k = 0;
        fspi_text save = t;
        if (n >= rows * cols)
            return fspi_diag_index(diag, n, fspi_text_fail(&t, diag, FSP_E_SYNTAX, "sample",
                                 "more than the %d x %d samples the size line gives", rows, cols));
        if (fspi_text_word(&t, &w, &wn) && wn == 3 && (w[0] == 'n' || w[0] == 'N') &&
            (w[1] == 'a' || w[1] == 'A') && (w[2] == 'n' || w[2] == 'N')) {
            if ((r = fspi_text_line_end(&t, "sample", diag)) != FSP_OK)
                return fspi_diag_index(diag, n, r);
            if (store)
                scan->valid[n] = 0;
            n++;
            continue;
        }
        t = save;
        while (k < 6 && !fspi_text_line_done(&t)) {
            if ((r = fspi_text_real(&t, &v[k], k < 3 ? "xyz" : "rgb", diag)) != FSP_OK)
                return fspi_diag_index(diag, n, r);
            k++;
        }
        if (!fspi_text_line_done(&t))
            return fspi_diag_index(diag, n, fspi_text_line_end(&t, "sample", diag));
        if (k != 3 && k != 6)
            return fspi_diag_index(diag, n, fspi_text_fail(&t, diag, FSP_E_SYNTAX, k < 3 ? "xyz" : "rgb",
                                 "sample %d: expected 3 coordinates or 3 coordinates and 3 colours, got %d values",
                                 n, k));
        if (color < 0)
            color = k == 6;
        else if (color != (k == 6))
            return fspi_diag_index(diag, n, fspi_text_fail(&t, diag, FSP_E_SYNTAX, "rgb",
                                 "sample %d: %s colour where earlier samples %s", n,
                                 k == 6 ? "has a" : "has no", color ? "have one" : "have none"));
        if (k == 6)
            for (i = 3; i < 6; i++)
                if (v[i] < 0.0 || v[i] > 1.0)
                    return fspi_diag_index(diag, n, fspi_text_fail(&t, diag, FSP_E_RANGE, "rgb",
                                         "sample %d: colour %g is outside 0..1", n, v[i]));
        if (store) {
            scan->xyz[n][0] = v[0];
            scan->xyz[n][1] = v[1];
            scan->xyz[n][2] = v[2];
            if (k == 6) {
                scan->rgb[n][0] = (float)v[3];
                scan->rgb[n][1] = (float)v[4];
                scan->rgb[n][2] = (float)v[5];
            }
            scan->valid[n] = 1;
        }
        n++;
    }
    if (n < rows * cols)
        return fspi_diag_index(diag, n, fspi_diag_fail(diag, FSP_E_TRUNCATED, t.line + 1, "sample",
                             "input ends after %d of %d samples", n, rows * cols));
    if (store)
        scan->has_color = color == 1;
    return FSP_OK;
}

fsp_result fsp_scan_read(fsp_scan *scan, const char *buf, size_t len, fsp_diag *diag)
{
    fsp_result r;
    assert(scan && (buf || len == 0));
    r = parse(scan, 0, buf, len, diag, NULL, NULL);
    if (r != FSP_OK)
        return r;
    return parse(scan, 1, buf, len, diag, NULL, NULL);
}

fsp_result fsp_scan_read_size(int *rows, int *cols, const char *buf, size_t len,
                              fsp_diag *diag)
{
    int r0 = 0, c0 = 0;
    fsp_result r;
    assert(rows && cols && (buf || len == 0));
    r = parse(NULL, 0, buf, len, diag, &r0, &c0);
    if (r != FSP_OK)
        return r;
    *rows = r0;
    *cols = c0;
    return FSP_OK;
}

fsp_result fsp_scan_write(const fsp_scan *scan, fsp_sink_fn sink, void *user)
{
    fspi_out o;
    int i, j, n = scan->rows * scan->cols;
    fspi_out_init(&o, sink, user);
    fspi_out_printf(&o, "facespline-grid 1\nsize %d %d\n", scan->rows, scan->cols);
    if (scan->has_cylinder) {
        fspi_out_printf(&o, "cylinder");
        for (i = 0; i < 4; i++)
            fspi_out_real(&o, scan->cylinder[i]);
        fspi_out_printf(&o, "\n");
    }
    for (i = 0; i < n && !o.failed; i++) {
        if (!scan->valid[i]) {
            fspi_out_printf(&o, "nan\n");
            continue;
        }
        char a[40], b[40], c[40];
        fspi_format_real(a, sizeof a, scan->xyz[i][0]);
        fspi_format_real(b, sizeof b, scan->xyz[i][1]);
        fspi_format_real(c, sizeof c, scan->xyz[i][2]);
        fspi_out_printf(&o, "%s %s %s", a, b, c);
        if (scan->has_color)
            for (j = 0; j < 3; j++)
                fspi_out_printf(&o, " %.9g", (double)scan->rgb[i][j]);
        fspi_out_printf(&o, "\n");
    }
    return fspi_out_finish(&o);
}

int fsp_scan_count_valid(const fsp_scan *scan)
{
    int i, n = scan->rows * scan->cols, k = 0;
    for (i = 0; i < n; i++)
        k += scan->valid[i] != 0;
    return k;
}

fsp_real fsp_points_span(const fsp_real (*xyz)[3], const unsigned char *valid, long n)
{
    fsp_real c[3] = { 0, 0, 0 }, big = 0, sum = 0;
    long i, m = 0;
    int k;
    /* Sums of coordinates over the largest one and of distances over the largest one, so
     * that neither the sums nor the squares leave the doubles' range. */
    for (i = 0; i < n; i++)
        if (!valid || valid[i])
            for (k = 0; k < 3; k++) {
                if (!isfinite(xyz[i][k]))
                    return NAN;
                big = fmax(big, fabs(xyz[i][k]));
            }
    if (!(big > 0))
        return 0;
    for (i = 0; i < n; i++)
        if (!valid || valid[i]) {
            for (k = 0; k < 3; k++)
                c[k] += xyz[i][k] / big;
            m++;
        }
    for (k = 0; k < 3; k++)
        c[k] = c[k] / (fsp_real)m * big;
    big = 0;
    for (i = 0; i < n; i++)
        if (!valid || valid[i])
            for (k = 0; k < 3; k++)
                big = fmax(big, fabs(xyz[i][k] - c[k]));
    if (!(big > 0))
        return 0;
    for (i = 0; i < n; i++)
        if (!valid || valid[i])
            for (k = 0; k < 3; k++) {
                fsp_real d = (xyz[i][k] - c[k]) / big;
                sum += d * d;
            }
    return big * sqrt(sum / (fsp_real)m);
}

int fsp_scan_point(const fsp_scan *scan, fsp_real row, fsp_real col, fsp_real p[3])
{
    int r0 = (int)floor(row), c0 = (int)floor(col), dr, dc, k;
    fsp_real w = 0, fr = row - r0, fc = col - c0, acc[3] = { 0, 0, 0 };
    if (!isfinite(row) || !isfinite(col) || row < -1 || col < -1 || row > scan->rows || col > scan->cols)
        return 0;
    for (dr = 0; dr < 2; dr++)
        for (dc = 0; dc < 2; dc++) {
            int r = r0 + dr, c = c0 + dc, i;
            fsp_real wk = (dr ? fr : 1 - fr) * (dc ? fc : 1 - fc);
            if (r < 0 || r >= scan->rows || c < 0 || c >= scan->cols || wk <= 0 || !scan->valid[i = r * scan->cols + c])
                continue;
            for (k = 0; k < 3; k++)
                acc[k] += wk * scan->xyz[i][k];
            w += wk;
        }
    if (!(w > 0))
        return 0;
    for (k = 0; k < 3; k++)
        p[k] = acc[k] / w;
    return 1;
}

/* One crossing of a grid column by an edge of a rim: its row and its depth. */
typedef struct rim_cross {
    fsp_real row, depth;
} rim_cross;

fsp_result fsp_scan_cut_cavity(fsp_scan *scan, int *dropped, const fsp_real (*rim)[5], int n,
                               const fsp_real dir[3], fsp_real behind)
{
    rim_cross x[FSP_CAVITY_RIM_MAX];
    fsp_real depth[FSP_CAVITY_RIM_MAX], d[3], len, big, cmin = HUGE_VAL, cmax = -HUGE_VAL;
    int a, k, c, c0, c1, count = 0;
    assert(scan && rim && dir);
    if (n < 3 || n > FSP_CAVITY_RIM_MAX || !isfinite(behind) || behind < 0)
        return FSP_E_RANGE;
    /* by its largest component first: a finite dir of any length neither overflows nor
     * underflows its squares */
    big = fmax(fabs(dir[0]), fmax(fabs(dir[1]), fabs(dir[2])));
    if (!isfinite(dir[0]) || !isfinite(dir[1]) || !isfinite(dir[2]) || !(big > 0))
        return FSP_E_RANGE;
    for (k = 0; k < 3; k++)
        d[k] = dir[k] / big;
    len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (k = 0; k < 3; k++)
        d[k] /= len;
    for (a = 0; a < n; a++) {
        for (k = 0; k < 5; k++)
            if (!isfinite(rim[a][k]))
                return FSP_E_RANGE;
        if (fabs(rim[a][0]) > FSP_CAVITY_RIM_SPAN || fabs(rim[a][1]) > FSP_CAVITY_RIM_SPAN)
            return FSP_E_RANGE;
        depth[a] = rim[a][2] * d[0] + rim[a][3] * d[1] + rim[a][4] * d[2];
        cmin = fmin(cmin, rim[a][1]);
        cmax = fmax(cmax, rim[a][1]);
    }
    /* the grid's columns the polygon spans, within the grid */
    c0 = cmin < 0 ? 0 : (int)ceil(cmin);
    c1 = cmax > scan->cols - 1 ? scan->cols - 1 : (int)floor(cmax);
    /* (the rim's rows and columns within +-FSP_CAVITY_RIM_SPAN: every conversion to int
     * and every crossing below is in range) */
    for (c = c0; c <= c1; c++) {
        int nx = 0, r, next = 0;
        /* the edges that cross column c, half-open at their ends so that a vertex on the
         * column is crossed once */
        for (a = 0; a < n; a++) {
            int b = (a + 1) % n;
            fsp_real ca = rim[a][1], cb = rim[b][1], t;
            if ((ca > c) == (cb > c))
                continue;
            t = ((fsp_real)c - ca) / (cb - ca);
            x[nx].row = rim[a][0] + t * (rim[b][0] - rim[a][0]);
            x[nx].depth = depth[a] + t * (depth[b] - depth[a]);
            nx++;
        }
        /* by row (insertion sort: a few crossings) */
        for (a = 1; a < nx; a++) {
            rim_cross v = x[a];
            for (k = a; k > 0 && x[k - 1].row > v.row; k--)
                x[k] = x[k - 1];
            x[k] = v;
        }
        if (nx < 2)
            continue;
        for (r = x[0].row < 0 ? 0 : (int)ceil(x[0].row); r < scan->rows && r <= x[nx - 1].row; r++) {
            size_t i = (size_t)r * (size_t)scan->cols + (size_t)c;
            fsp_real s, ref;
            /* next: the crossings above row r (row < r) */
            while (next < nx && x[next].row < r)
                next++;
            if (next % 2 == 0 || next == nx || !scan->valid[i])
                continue;
            ref = fmin(x[next - 1].depth, x[next].depth);
            s = scan->xyz[i][0] * d[0] + scan->xyz[i][1] * d[1] + scan->xyz[i][2] * d[2];
            if (s < ref - behind) {
                scan->valid[i] = 0;
                count++;
            }
        }
    }
    if (dropped)
        *dropped = count;
    return FSP_OK;
}
