/* src/mask.c — the canonical mask: knots, evaluation, trims, file format. */
#include <assert.h>
#include <float.h>
#include <math.h>
#include <string.h>

#include "facespline/mask.h"
#include "facespline/refine.h"
#include "text_int.h"

static const fsp_real knots_u[FSP_MASK_KNOTS_U] = { 0, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9,
                                                    10, 10, 10, 10 };
static const fsp_real knots_w[FSP_MASK_KNOTS_W] = { 0, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10,
                                                    11, 12, 13, 13, 13, 13 };

const fsp_real *fsp_mask_knots_u(void)
{
    return knots_u;
}

const fsp_real *fsp_mask_knots_w(void)
{
    return knots_w;
}

void fsp_mask_surface(const fsp_mask *mask, fsp_surface *s)
{
    s->cp = &mask->cp[0][0][0];
    s->rows = FSP_MASK_ROWS;
    s->cols = FSP_MASK_COLS;
    s->dim = FSP_MASK_DIM;
    s->knots_u = knots_u;
    s->knots_w = knots_w;
    s->order_u = s->order_w = FSP_MASK_ORDER;
}

void fsp_mask_init(fsp_mask *mask)
{
    memset(mask, 0, sizeof *mask);
}

static void add_trim(fsp_mask *m, const char *name, fsp_real uc, fsp_real wc, fsp_real ru,
                     fsp_real rw, int lens)
{
    fsp_trim *t = &m->trims[m->ntrims++];
    const int n = 40;
    int i;
    memset(t, 0, sizeof *t);
    strncpy(t->name, name, sizeof t->name - 1);
    t->n = n;
    for (i = 0; i < n; i++) {
        fsp_real a = 6.283185307179586 * (fsp_real)i / (fsp_real)n;
        fsp_real c = cos(a), s = sin(a);
        /* A lens (mouth) narrows to points at the corners; an ellipse (eye) does not. */
        fsp_real squash = lens ? sqrt(fabs(c) < 1.0 ? 1.0 - c * c : 0.0) : 1.0;
        t->uw[i][0] = uc + ru * s * (lens ? squash : 1.0);
        t->uw[i][1] = wc + rw * c;
    }
}

void fsp_mask_default_trims(fsp_mask *mask)
{
    /* Eyes: ellipses around the eye-centre control points (u = 4; w = 5 and 8), about
     * one control spacing wide. Mouth: a lens between the corner points (u = 7; w = 5..8)
     * whose tips are the mouth corners. The holes follow the mask as it animates because
     * they are drawn in parameter space. */
    mask->ntrims = 0;
    add_trim(mask, "right_eye", 4.0, 5.0, 0.32, 0.62, 0);
    add_trim(mask, "left_eye", 4.0, 8.0, 0.32, 0.62, 0);
    add_trim(mask, "mouth", 7.0, 6.5, 0.28, 1.45, 1);
}

/* 1 when segments ab and cd meet (touching counts: the caller passes edges that share no vertex). */
static int segments_cross(const fsp_real a[2], const fsp_real b[2], const fsp_real c[2],
                          const fsp_real d[2])
{
    fsp_real d1 = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    fsp_real d2 = (b[0] - a[0]) * (d[1] - a[1]) - (b[1] - a[1]) * (d[0] - a[0]);
    fsp_real d3 = (d[0] - c[0]) * (a[1] - c[1]) - (d[1] - c[1]) * (a[0] - c[0]);
    fsp_real d4 = (d[0] - c[0]) * (b[1] - c[1]) - (d[1] - c[1]) * (b[0] - c[0]);
    int q;
    for (q = 0; q < 2; q++) /* the boxes overlap (collinear edges apart do not cross) */
        if (fmax(a[q], b[q]) < fmin(c[q], d[q]) || fmax(c[q], d[q]) < fmin(a[q], b[q]))
            return 0;
    return ((d1 <= 0 && d2 >= 0) || (d1 >= 0 && d2 <= 0)) &&
           ((d3 <= 0 && d4 >= 0) || (d3 >= 0 && d4 <= 0));
}

fsp_result fsp_mask_trim_spline(fsp_trim *trim, const char *name, const fsp_real (*uw)[2], int n,
                                int steps)
{
    fsp_real v[FSP_TRIM_MAX_POINTS][2];
    int i, j, m, q;
    if (n < 3 || steps < 1 || n > FSP_TRIM_MAX_POINTS / steps)
        return FSP_E_RANGE;
    for (i = 0; i < n; i++)
        if (!isfinite(uw[i][0]) || !isfinite(uw[i][1]))
            return FSP_E_NOT_FINITE;
    m = n * steps;
    for (i = 0; i < n; i++) {
        /* the span from point i to i + 1, with i - 1 and i + 2 beside it (Barry and
         * Goldman's pyramid over the knots t0 < t1 < t2 < t3) */
        const fsp_real *p[4];
        fsp_real t[4];
        for (q = 0; q < 4; q++)
            p[q] = uw[(i + n - 1 + q) % n];
        t[0] = 0;
        for (q = 1; q < 4; q++) {
            fsp_real du = p[q][0] - p[q - 1][0], dw = p[q][1] - p[q - 1][1];
            fsp_real h = sqrt(sqrt(du * du + dw * dw));
            if (!(h > 0))
                return FSP_E_DEGENERATE;
            t[q] = t[q - 1] + h;
        }
        for (j = 0; j < steps; j++) {
            fsp_real s = t[1] + (t[2] - t[1]) * (fsp_real)j / (fsp_real)steps;
            for (q = 0; q < 2; q++) {
                fsp_real a1 = ((t[1] - s) * p[0][q] + (s - t[0]) * p[1][q]) / (t[1] - t[0]);
                fsp_real a2 = ((t[2] - s) * p[1][q] + (s - t[1]) * p[2][q]) / (t[2] - t[1]);
                fsp_real a3 = ((t[3] - s) * p[2][q] + (s - t[2]) * p[3][q]) / (t[3] - t[2]);
                fsp_real b1 = ((t[2] - s) * a1 + (s - t[0]) * a2) / (t[2] - t[0]);
                fsp_real b2 = ((t[3] - s) * a2 + (s - t[1]) * a3) / (t[3] - t[1]);
                v[i * steps + j][q] = j ? ((t[2] - s) * b1 + (s - t[1]) * b2) / (t[2] - t[1])
                                        : p[1][q];
            }
        }
    }
    for (i = 0; i < m; i++)
        if (!(v[i][0] >= 0 && v[i][0] <= 10 && v[i][1] >= 0 && v[i][1] <= 13))
            return FSP_E_RANGE;
    /* every pair of edges that do not share a vertex */
    for (i = 0; i < m; i++)
        for (j = i + 2; j < m; j++)
            if ((i || j != m - 1) && segments_cross(v[i], v[(i + 1) % m], v[j], v[(j + 1) % m]))
                return FSP_E_DEGENERATE;
    memset(trim, 0, sizeof *trim);
    strncpy(trim->name, name, sizeof trim->name - 1);
    trim->n = m;
    memcpy(trim->uw, v, sizeof v[0] * (size_t)m);
    return FSP_OK;
}

fsp_result fsp_mask_trim_remove(fsp_mask *mask, const char *name)
{
    int k;
    for (k = 0; k < mask->ntrims; k++)
        if (!strncmp(mask->trims[k].name, name, sizeof mask->trims[k].name))
            break;
    if (k == mask->ntrims)
        return FSP_E_UNKNOWN_NAME;
    memmove(&mask->trims[k], &mask->trims[k + 1], sizeof mask->trims[0] * (size_t)(mask->ntrims - k - 1));
    mask->ntrims--;
    memset(&mask->trims[mask->ntrims], 0, sizeof mask->trims[0]);
    return FSP_OK;
}

void fsp_mask_eval2(const fsp_mask *mask, fsp_real u, fsp_real w, fsp_real point[FSP_MASK_DIM],
                    fsp_real du[FSP_MASK_DIM], fsp_real dw[FSP_MASK_DIM],
                    fsp_real duu[FSP_MASK_DIM], fsp_real duw[FSP_MASK_DIM],
                    fsp_real dww[FSP_MASK_DIM])
{
    fsp_surface s;
    fsp_real *out[6];
    fsp_real off[6][3];
    int k, c;
    fsp_mask_surface(mask, &s);
    fsp_surface_eval2(&s, u, w, point, du, dw, duu, duw, dww);
    if (mask->noverlays == 0)
        return;
    fsp_refine_offset(mask, NULL, u, w, off);
    out[0] = point;
    out[1] = du;
    out[2] = dw;
    out[3] = duu;
    out[4] = duw;
    out[5] = dww;
    for (k = 0; k < 6; k++)
        if (out[k])
            for (c = 0; c < 3; c++)
                out[k][c] += off[k][c];
}

void fsp_mask_eval(const fsp_mask *mask, fsp_real u, fsp_real w, fsp_real point[FSP_MASK_DIM],
                   fsp_real du[FSP_MASK_DIM], fsp_real dw[FSP_MASK_DIM])
{
    fsp_mask_eval2(mask, u, w, point, du, dw, NULL, NULL, NULL);
}

int fsp_mask_trim_at(const fsp_mask *mask, fsp_real u, fsp_real w)
{
    int k;
    for (k = 0; k < mask->ntrims; k++) {
        const fsp_trim *t = &mask->trims[k];
        int i, j, inside = 0;
        for (i = 0, j = t->n - 1; i < t->n; j = i++) {
            fsp_real ui = t->uw[i][0], wi = t->uw[i][1], uj = t->uw[j][0], wj = t->uw[j][1];
            if ((wi > w) != (wj > w) && u < (uj - ui) * (w - wi) / (wj - wi) + ui)
                inside = !inside;
        }
        if (inside)
            return k;
    }
    return -1;
}

void fsp_mask_feature_points(const fsp_mask *mask, fsp_real p[FSP_FEATURE_COUNT][3])
{
    int f, r, c;
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        fsp_feature_cp((fsp_feature)f, &r, &c);
        p[f][0] = mask->cp[r][c][0];
        p[f][1] = mask->cp[r][c][1];
        p[f][2] = mask->cp[r][c][2];
    }
}

/* ---- facespline-mask 1 ---- */

static fsp_result read_knots(fspi_text *t, const fsp_real *want, int n, const char *field,
                             fsp_diag *diag)
{
    int i;
    fsp_result r;
    for (i = 0; i < n; i++) {
        fsp_real v;
        if ((r = fspi_text_real(t, &v, field, diag)) != FSP_OK)
            return r;
        if (v != want[i])
            return fspi_text_fail(t, diag, FSP_E_UNSUPPORTED, field,
                                 "%s: knot %d is %g; only the canonical clamped uniform knots are supported",
                                 field, i, v);
    }
    return fspi_text_line_end(t, field, diag);
}

/* Reads a real into *v (a syntax error names `field`) and refuses one above bound in
 * magnitude, naming `value` (the coordinate) and the value's column. */
static fsp_result read_bounded(fspi_text *t, fsp_real *v, fsp_real bound, const char *field,
                               const char *value, fsp_diag *diag)
{
    fsp_result r = fspi_text_real(t, v, field, diag);
    if (r == FSP_OK && fabs(*v) > bound) {
        while (t->lp > t->line_start && !strchr(" \t\r\f\v", t->lp[-1]))
            t->lp--; /* back to the value's first character */
        return fspi_text_fail(t, diag, FSP_E_RANGE, value, "%g is more than %g in magnitude", *v,
                              bound);
    }
    return r;
}

/* "overlay NAME LEVEL U0 U1 W0 W1", then one line "I J O1 O2 O3" per free control point
 * in row-major order. */
static fsp_result read_overlay(fsp_mask *m, fspi_text *t, fsp_real bound, fsp_diag *diag)
{
    char name[FSP_NAME_MAX];
    int level, rect[4], k, i, j, n, line = t->line;
    fsp_result r;
    fsp_overlay *o;
    if ((r = fspi_text_name(t, name, sizeof name, "overlay", diag)) != FSP_OK ||
        (r = fspi_text_int(t, 1, FSP_REFINE_MAX_LEVEL, &level, "overlay level", diag)) != FSP_OK)
        return r;
    for (k = 0; k < 4; k++)
        if ((r = fspi_text_int(t, 0, k < 2 ? (long)FSP_MASK_UMAX : (long)FSP_MASK_WMAX, &rect[k],
                               "overlay spans", diag)) != FSP_OK)
            return r;
    if ((r = fspi_text_line_end(t, "overlay", diag)) != FSP_OK)
        return r;
    if ((r = fsp_refine_add(m, name, level, rect, diag)) != FSP_OK) {
        if (diag) {
            diag->line = line;
            diag->column = 1;
        }
        return r;
    }
    o = &m->overlays[m->noverlays - 1];
    n = o->rows * o->cols;
    for (k = 0; k < n; k++) {
        fsp_real *v = m->ocp[o->first + k];
        if (!fspi_text_next_line(t))
            return fspi_diag_fail(diag, FSP_E_TRUNCATED, t->line + 1, "overlay",
                                 "overlay '%s' ends after %d of %d control points", name, k, n);
        if ((r = fspi_text_int(t, 0, o->rows - 1, &i, "overlay row", diag)) != FSP_OK ||
            (r = fspi_text_int(t, 0, o->cols - 1, &j, "overlay column", diag)) != FSP_OK)
            return r;
        if (i * o->cols + j != k)
            return fspi_text_fail(t, diag, FSP_E_ORDER, "overlay",
                                 "overlay '%s': control point (%d, %d) where (%d, %d) was due (row-major order)",
                                 name, i, j, k / o->cols, k % o->cols);
        for (i = 0; i < 3; i++)
            if ((r = read_bounded(t, &v[i], bound, "overlay offset", "overlay offset", diag)) != FSP_OK)
                return r;
        if ((r = fspi_text_line_end(t, "overlay", diag)) != FSP_OK)
            return r;
    }
    return FSP_OK;
}

fsp_result fsp_mask_read(fsp_mask *mask, const char *buf, size_t len, fsp_diag *diag)
{
    return fsp_mask_read_within(mask, buf, len, DBL_MAX, diag);
}

fsp_result fsp_mask_read_within(fsp_mask *mask, const char *buf, size_t len, fsp_real bound,
                                fsp_diag *diag)
{
    /* Parsed into a local copy and stored only when the whole file is good. */
    static const char *const required[4] = { "order", "size", "knots-u", "knots-w" };
    static const char *const cp_field[FSP_MASK_DIM] = { "cp x", "cp y", "cp z", "cp s", "cp t" };
    fsp_mask m;
    fspi_text t;
    fsp_result r;
    int seen[4] = { 0 }, cps = 0, i, version = 1;
    unsigned char have[FSP_MASK_ROWS][FSP_MASK_COLS];
    assert(mask && (buf || len == 0) && bound > 0);
    memset(have, 0, sizeof have);
    fsp_mask_init(&m);
    fspi_text_init(&t, buf, len);
    if ((r = fspi_text_header_versions(&t, "facespline-mask", 1, 2, &version, diag)) != FSP_OK)
        return r;
    while (fspi_text_next_line(&t)) {
        const char *w;
        size_t n;
        char kw[16];
        int k;
        fspi_text_word(&t, &w, &n);
        if (memchr(w, '\0', n))
            n = 0; /* not a keyword: strcmp would stop at the NUL ("cp\0junk") */
        if (n >= sizeof kw)
            n = sizeof kw - 1;
        memcpy(kw, w, n);
        kw[n] = '\0';
        for (k = 0; k < 4; k++)
            if (!strcmp(kw, required[k]))
                break;
        if (k < 4) {
            int a, b;
            if (seen[k])
                return fspi_text_fail(&t, diag, FSP_E_DUPLICATE, kw, "%s given twice", kw);
            seen[k] = t.line;
            if (k == 0 || k == 1) {
                if ((r = fspi_text_count(&t, 1, 1000000, &a, kw, diag)) != FSP_OK ||
                    (r = fspi_text_count(&t, 1, 1000000, &b, kw, diag)) != FSP_OK ||
                    (r = fspi_text_line_end(&t, kw, diag)) != FSP_OK)
                    return r;
                if (k == 0 && (a != FSP_MASK_ORDER || b != FSP_MASK_ORDER))
                    return fspi_text_fail(&t, diag, FSP_E_UNSUPPORTED, kw,
                                         "order %d %d: only the canonical order 4 4 is supported", a, b);
                if (k == 1 && (a != FSP_MASK_ROWS || b != FSP_MASK_COLS))
                    return fspi_text_fail(&t, diag, FSP_E_UNSUPPORTED, kw,
                                         "size %d %d: only the canonical 13 x 16 net is supported", a, b);
            } else if ((r = read_knots(&t, k == 2 ? knots_u : knots_w,
                                       k == 2 ? FSP_MASK_KNOTS_U : FSP_MASK_KNOTS_W, kw, diag)) != FSP_OK) {
                return r;
            }
        } else if (!strcmp(kw, "cp")) {
            int row, col;
            fsp_real v[FSP_MASK_DIM];
            if ((r = fspi_text_int(&t, 0, FSP_MASK_ROWS - 1, &row, "cp", diag)) != FSP_OK ||
                (r = fspi_text_int(&t, 0, FSP_MASK_COLS - 1, &col, "cp", diag)) != FSP_OK)
                return r;
            for (i = 0; i < FSP_MASK_DIM; i++)
                if ((r = read_bounded(&t, &v[i], bound, "cp", cp_field[i], diag)) != FSP_OK)
                    return r;
            if ((r = fspi_text_line_end(&t, "cp", diag)) != FSP_OK)
                return r;
            if (have[row][col])
                return fspi_diag_index(diag, row * FSP_MASK_COLS + col,
                                       fspi_text_fail(&t, diag, FSP_E_DUPLICATE, "cp",
                                                      "control point (%d, %d) given twice", row, col));
            have[row][col] = 1;
            memcpy(m.cp[row][col], v, sizeof v);
            cps++;
        } else if (!strcmp(kw, "trim")) {
            fsp_trim *tr;
            int np, j;
            if (m.ntrims >= FSP_TRIM_MAX)
                return fspi_text_fail(&t, diag, FSP_E_TOO_LARGE, "trim",
                                     "more than %d trims", FSP_TRIM_MAX);
            tr = &m.trims[m.ntrims];
            if ((r = fspi_text_name(&t, tr->name, sizeof tr->name, "trim", diag)) != FSP_OK)
                return r;
            for (j = 0; j < m.ntrims; j++)
                if (!strcmp(m.trims[j].name, tr->name))
                    return fspi_text_fail(&t, diag, FSP_E_DUPLICATE, "trim",
                                         "trim '%s' given twice", tr->name);
            if ((r = fspi_text_count(&t, 3, FSP_TRIM_MAX_POINTS, &np, "trim", diag)) != FSP_OK)
                return r;
            if ((r = fspi_text_line_end(&t, "trim", diag)) != FSP_OK)
                return r;
            for (j = 0; j < np; j++) {
                if (!fspi_text_next_line(&t))
                    return fspi_diag_fail(diag, FSP_E_TRUNCATED, t.line + 1, "trim",
                                         "trim '%s' ends after %d of %d points", tr->name, j, np);
                if ((r = fspi_text_real(&t, &tr->uw[j][0], "trim u", diag)) != FSP_OK ||
                    (r = fspi_text_real(&t, &tr->uw[j][1], "trim w", diag)) != FSP_OK ||
                    (r = fspi_text_line_end(&t, "trim", diag)) != FSP_OK)
                    return r;
                if (tr->uw[j][0] < 0 || tr->uw[j][0] > FSP_MASK_UMAX || tr->uw[j][1] < 0 ||
                    tr->uw[j][1] > FSP_MASK_WMAX)
                    return fspi_text_fail(&t, diag, FSP_E_RANGE, "trim",
                                         "trim point (%g, %g) is outside the domain [0,10] x [0,13]",
                                         tr->uw[j][0], tr->uw[j][1]);
            }
            tr->n = np;
            m.ntrims++;
        } else if (!strcmp(kw, "overlay")) {
            if (version < 2) {
                t.lp = w;
                return fspi_text_fail(&t, diag, FSP_E_VERSION, "overlay",
                                     "overlays need 'facespline-mask 2' (this file says 1)");
            }
            if ((r = read_overlay(&m, &t, bound, diag)) != FSP_OK)
                return r;
        } else if (!strcmp(kw, "texture")) {
            if (m.texture[0])
                return fspi_text_fail(&t, diag, FSP_E_DUPLICATE, "texture", "texture given twice");
            if ((r = fspi_text_name(&t, m.texture, sizeof m.texture, "texture", diag)) != FSP_OK ||
                (r = fspi_text_line_end(&t, "texture", diag)) != FSP_OK)
                return r;
        } else {
            t.lp = w;
            return fspi_text_fail(&t, diag, FSP_E_SYNTAX, kw, "unknown entry '%s'", t.word);
        }
    }
    for (i = 0; i < 4; i++)
        if (!seen[i])
            return fspi_diag_fail(diag, FSP_E_MISSING, t.line, required[i], "no '%s' line",
                                 required[i]);
    if (cps != FSP_MASK_CPS) {
        int row, col;
        for (row = 0; row < FSP_MASK_ROWS; row++)
            for (col = 0; col < FSP_MASK_COLS; col++)
                if (!have[row][col])
                    return fspi_diag_index(diag, row * FSP_MASK_COLS + col,
                                           fspi_diag_fail(diag, FSP_E_MISSING, t.line, "cp",
                                                          "control point (%d, %d) is missing (%d of %d given)",
                                                          row, col, cps, FSP_MASK_CPS));
    }
    *mask = m;
    return FSP_OK;
}

fsp_result fsp_mask_write(const fsp_mask *mask, fsp_sink_fn sink, void *user)
{
    fspi_out o;
    int r, c, i, k;
    fspi_out_init(&o, sink, user);
    /* Version 1 unless there are overlays: a plain mask reads in every reader. */
    fspi_out_printf(&o, "facespline-mask %d\norder %d %d\nsize %d %d            # rows, columns\nknots-u",
                   mask->noverlays ? 2 : 1, FSP_MASK_ORDER, FSP_MASK_ORDER, FSP_MASK_ROWS, FSP_MASK_COLS);
    for (i = 0; i < FSP_MASK_KNOTS_U; i++)
        fspi_out_printf(&o, " %g", knots_u[i]);
    fspi_out_printf(&o, "\nknots-w");
    for (i = 0; i < FSP_MASK_KNOTS_W; i++)
        fspi_out_printf(&o, " %g", knots_w[i]);
    fspi_out_printf(&o, "\n# cp ROW COL X Y Z S T\n");
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++) {
            fspi_out_printf(&o, "cp %d %d", r, c);
            for (i = 0; i < FSP_MASK_DIM; i++)
                fspi_out_real(&o, mask->cp[r][c][i]);
            fspi_out_printf(&o, "\n");
        }
    for (k = 0; k < mask->ntrims; k++) {
        const fsp_trim *t = &mask->trims[k];
        fspi_out_printf(&o, "trim %s %d\n", t->name, t->n);
        for (i = 0; i < t->n; i++) {
            fspi_out_real(&o, t->uw[i][0]);
            fspi_out_real(&o, t->uw[i][1]);
            fspi_out_printf(&o, "\n");
        }
    }
    for (k = 0; k < mask->noverlays; k++) {
        const fsp_overlay *ov = &mask->overlays[k];
        fspi_out_printf(&o, "overlay %s %d %d %d %d %d    # %d x %d offsets: I J E1 E2 N\n", ov->name,
                       ov->level, ov->u0, ov->u1, ov->w0, ov->w1, ov->rows, ov->cols);
        for (r = 0; r < ov->rows; r++)
            for (c = 0; c < ov->cols; c++) {
                fspi_out_printf(&o, "%d %d", r, c);
                for (i = 0; i < 3; i++)
                    fspi_out_real(&o, mask->ocp[ov->first + r * ov->cols + c][i]);
                fspi_out_printf(&o, "\n");
            }
    }
    if (mask->texture[0])
        fspi_out_printf(&o, "texture %s\n", mask->texture);
    return fspi_out_finish(&o);
}
