/* tools/cmd_au_learn.c — facerender au learn: action units measured from blend shapes.
 *
 * The neutral mesh is scanned on a full cylindrical grid about its own y axis (as
 * `facerender import --axis` does), its four characteristic points (a landmarks file on
 * that grid) set a face window (eyes at 40 % of its height, mouth
 * corners at 70 %, width 13/3 of the eye and mouth spacing: the canonical mask's
 * proportions), the window is scanned at R x C and fitted with pinned parameters. Every
 * blend shape is scanned with the neutral's scanner settings and fitted with the same
 * parameters; the AU is the difference of the two fits' control points in the neutral
 * mask's face frame.
 *
 * A blend shape has the neutral's vertices, so "scanned" here means: every sample of the
 * neutral's scan is the point of a triangle at some barycentric coordinates, and the
 * shape's sample is the same point of the same triangle of the shape (the scanner
 * interpolates the vertex displacements as it interpolates texture coordinates). A sample
 * follows its skin point, not the scanner's ray: an opened mouth does not show the scanner
 * its inside, and a lip corner that slides along the skin moves its samples with it. The
 * fits use no parameter correction, so the difference of the two fits is the
 * least-squares fit of the displacement alone (the fit is linear in the data): an
 * expression carried by another identity gives the same AU up to the change of frame. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "files.h"
#include "tool.h"

#define LEARN_MAX_SHAPES 48
/* A control point belongs to an AU when it moves at least this fraction of the AU's
 * largest displacement (at most FSP_AU_CP_MAX of them, the largest). */
#define LEARN_KEEP_FRACTION 0.02

typedef struct learn_opts {
    const char *neutral, *out, *landmarks;
    const char *path[LEARN_MAX_SHAPES];
    char id[LEARN_MAX_SHAPES][FSP_AU_ID_MAX];
    int nshapes;
    fsp_cylinder_desc cyl;  /* rows, cols, axis */
    double smooth;
} learn_opts;

static int usage(FILE *f)
{
    fprintf(f, "usage: facerender au learn --neutral MESH --landmarks FILE.fsl --shape AU=MESH [--shape AU=MESH ...]\n"
               "                           -o TABLE.fau [--rows R] [--cols C] [--axis X Z | --axis auto]\n"
               "                           [--smooth LAMBDA]\n"
               "Learns action units from blend shapes of a neutral mesh (same vertices). The landmarks\n"
               "are the neutral's four characteristic points on the grid `facerender import MESH --axis`\n"
               "makes with the same --rows, --cols and axis (default --axis 0 0). AU is a FACS\n"
               "identifier: 1, 12L, 20R, ...\n");
    return f == stdout ? TOOL_EXIT_OK : TOOL_EXIT_USAGE;
}

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), k = strlen(suffix);
    return n >= k && !strcmp(s + n - k, suffix);
}

/* Positions and triangles of a mesh file, on the heap (count pass, then store pass). */
static int load_mesh(fsp_mesh *m, const char *path)
{
    size_t len;
    char *buf;
    fsp_diag diag = { 0, 0, -1, "", "" };
    fsp_result r;
    int vtk = ends_with(path, ".vtk"), ply = ends_with(path, ".ply");
    fsp_result (*read)(fsp_mesh *, const char *, size_t, fsp_diag *) =
        vtk ? fsp_mesh_read_vtk : ply ? fsp_mesh_read_ply : fsp_mesh_read_obj;
    memset(m, 0, sizeof *m);
    if (!vtk && !ply && !ends_with(path, ".obj")) {
        tool_error("%s: unknown mesh format (expected .obj, .ply or .vtk)", path);
        return -1;
    }
    if (!(buf = tool_read_file(path, &len)))
        return -1;
    r = read(m, buf, len, &diag);
    if (r == FSP_OK) {
        m->max_vertices = m->nvertices;
        m->max_triangles = m->ntriangles;
        m->positions = malloc(sizeof *m->positions * (size_t)(m->nvertices + 1));
        m->triangles = malloc(sizeof *m->triangles * (size_t)(m->ntriangles + 1));
        if (!m->positions || !m->triangles) {
            tool_error("%s: out of memory", path);
            free(buf);
            return -1;
        }
        r = read(m, buf, len, &diag);
    }
    free(buf);
    if (r != FSP_OK) {
        tool_report(path, r, &diag);
        return -1;
    }
    return 0;
}

static void free_mesh(fsp_mesh *m)
{
    free(m->positions);
    free(m->texcoords);
    free(m->triangles);
    memset(m, 0, sizeof *m);
}

static int parse_args(learn_opts *o, int argc, char **argv)
{
    int i, k;
    long n;
    memset(o, 0, sizeof *o);
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help"))
            return usage(stdout) + 100;
        if (i + 1 >= argc) {
            tool_error("au learn: unknown option or missing value '%s'", a);
            return TOOL_EXIT_USAGE;
        }
        if (!strcmp(a, "--neutral")) {
            o->neutral = argv[++i];
        } else if (!strcmp(a, "-o")) {
            o->out = argv[++i];
        } else if (!strcmp(a, "--landmarks")) {
            o->landmarks = argv[++i];
        } else if (!strcmp(a, "--shape")) {
            const char *v = argv[++i], *eq = strchr(v, '=');
            size_t idlen = eq ? (size_t)(eq - v) : 0;
            if (!eq || !eq[1]) {
                tool_error("--shape '%s': expected AU=MESH", v);
                return TOOL_EXIT_USAGE;
            }
            if (idlen >= FSP_AU_ID_MAX || !fsp_au_id_side(v, idlen)) {
                tool_error("--shape '%s': '%.*s' is not an AU identifier (a FACS number 1..%d, "
                           "optionally followed by L or R: 1, 12L, 20R)",
                           v, (int)idlen, v, FSP_AU_NUMBER_MAX);
                return TOOL_EXIT_USAGE;
            }
            if (o->nshapes >= LEARN_MAX_SHAPES) {
                tool_error("--shape: at most %d shapes", LEARN_MAX_SHAPES);
                return TOOL_EXIT_USAGE;
            }
            memcpy(o->id[o->nshapes], v, idlen);
            o->id[o->nshapes][idlen] = '\0';
            for (k = 0; k < o->nshapes; k++) {
                const char *p = o->id[k], *q = o->id[o->nshapes];
                size_t lp = strlen(p), lq = strlen(q);
                int bp = fsp_au_id_side(p, lp) != 'B', bq = fsp_au_id_side(q, lq) != 'B';
                /* the same AU twice, or a bilateral AU and one of its halves */
                if (!strcmp(p, q) || (bp != bq && lp - (size_t)bp == lq - (size_t)bq &&
                                      !strncmp(p, q, lp - (size_t)bp))) {
                    tool_error("--shape '%s': AU %s is already given by --shape %s=%s", v, q, p, o->path[k]);
                    return TOOL_EXIT_USAGE;
                }
            }
            o->path[o->nshapes++] = eq + 1;
        } else if (!strcmp(a, "--rows") || !strcmp(a, "--cols")) {
            if (tool_parse_int(argv[i + 1], 8, FSP_SCAN_MAX_ROWS, &n) != 0) {
                tool_error("%s: '%s' is not an integer in 8..%d", a, argv[i + 1], FSP_SCAN_MAX_ROWS);
                return TOOL_EXIT_USAGE;
            }
            if (!strcmp(a, "--rows"))
                o->cyl.rows = (int)n;
            else
                o->cyl.cols = (int)n;
            i++;
        } else if (!strcmp(a, "--axis") && !strcmp(argv[i + 1], "auto")) {
            o->cyl.axis_auto = 1;
            i++;
        } else if (!strcmp(a, "--axis") && i + 2 < argc) {
            if (tool_parse_real(argv[i + 1], &o->cyl.axis_x) != 0 ||
                tool_parse_real(argv[i + 2], &o->cyl.axis_z) != 0) {
                tool_error("--axis: expected two numbers X Z, or auto");
                return TOOL_EXIT_USAGE;
            }
            i += 2;
        } else if (!strcmp(a, "--smooth")) {
            double x;
            if (tool_parse_real(argv[i + 1], &x) != 0 || !(x >= 0) || x > 1e6) {
                tool_error("--smooth: '%s' is not a number in [0, 1e6]", argv[i + 1]);
                return TOOL_EXIT_USAGE;
            }
            o->smooth = x > 0 ? x : FSP_FIT_SMOOTH_NONE;
            i++;
        } else {
            tool_error("au learn: unknown option '%s'", a);
            return TOOL_EXIT_USAGE;
        }
    }
    if (!o->neutral || !o->out || !o->nshapes) {
        tool_error("au learn needs --neutral MESH, at least one --shape AU=MESH and -o TABLE.fau");
        return TOOL_EXIT_USAGE;
    }
    if (!o->landmarks) {
        tool_error("au learn needs --landmarks FILE.fsl (the neutral's characteristic points on its "
                   "`facerender import --axis` grid)");
        return TOOL_EXIT_USAGE;
    }
    return 0;
}

/* The face window of the neutral from its landmarks on the full grid, and the landmarks
 * in the window's grid coordinates. 0 on success. */
static int face_window(fsp_cylinder_desc *win, fsp_landmarks *lm_win, const fsp_scan *full,
                       const fsp_landmarks *lm, const learn_opts *o)
{
    fsp_real y[FSP_FEATURE_COUNT], th[FSP_FEATURE_COUNT], ye, ym, h, spacing, mid, half;
    fsp_real ylo = full->cylinder[0] + (full->rows - 1) * full->cylinder[1];
    fsp_real thlo = full->cylinder[2], thhi = full->cylinder[2] + (full->cols - 1) * full->cylinder[3];
    fsp_real dy, dth;
    int f;
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        y[f] = full->cylinder[0] + lm->row[f] * full->cylinder[1];
        th[f] = full->cylinder[2] + lm->col[f] * full->cylinder[3];
    }
    ye = 0.5 * (y[FSP_RIGHT_EYE] + y[FSP_LEFT_EYE]);
    ym = 0.5 * (y[FSP_RIGHT_MOUTH] + y[FSP_LEFT_MOUTH]);
    spacing = 0.5 * (th[FSP_LEFT_EYE] - th[FSP_RIGHT_EYE] + th[FSP_LEFT_MOUTH] - th[FSP_RIGHT_MOUTH]);
    if (!(full->cylinder[1] < 0) || !(full->cylinder[3] > 0) || !(ye > ym) || !(spacing > 0)) {
        tool_error("%s: the characteristic points span no face on the grid of %s", o->landmarks, o->neutral);
        return -1;
    }
    h = (ye - ym) / 0.3;
    *win = o->cyl;
    win->range_given = 1;
    win->y_top = fmin(ye + 0.4 * h, full->cylinder[0]);
    win->y_bottom = fmax(ye + 0.4 * h - h, ylo);
    mid = 0.25 * (th[0] + th[1] + th[2] + th[3]);
    half = spacing * FSP_MASK_WMAX / 6;
    win->theta0 = fmax(mid - half, thlo);
    win->theta1 = fmin(mid + half, thhi);
    win->rows = full->rows;
    win->cols = full->cols;
    dy = (win->y_bottom - win->y_top) / (win->rows - 1);
    dth = (win->theta1 - win->theta0) / (win->cols - 1);
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        lm_win->row[f] = (y[f] - win->y_top) / dy;
        lm_win->col[f] = (th[f] - win->theta0) / dth;
    }
    return 0;
}

static int fit_mask(fsp_mask *mask, const fsp_scan *scan, const fsp_params *params, const learn_opts *o,
                    const char *what)
{
    fsp_fit_desc desc;
    fsp_diag diag = { 0, 0, -1, "", "" };
    size_t size = fsp_fit_workspace_size(scan);
    void *work = malloc(size);
    fsp_result r;
    if (!work) {
        tool_error("out of memory");
        return -1;
    }
    memset(&desc, 0, sizeof desc);
    desc.smooth = o->smooth;
    fsp_mask_init(mask);
    fsp_mask_default_trims(mask);
    r = fsp_fit_grid(mask, scan, params, &desc, work, size, NULL, &diag);
    free(work);
    if (r != FSP_OK) {
        tool_report(what, r, &diag);
        return -1;
    }
    return 0;
}

/* The shape's grid: the neutral's samples moved by the shape's vertex displacements,
 * interpolated at each sample's point of the neutral's surface by the scanner (as texture
 * coordinates: x y, then z). `st` holds a grid of pairs; nm->texcoords nvertices pairs. */
static int shape_scan(fsp_scan *shape, fsp_scan *tmp, const fsp_scan *neutral, fsp_mesh *nm,
                      const fsp_mesh *sm, const fsp_cylinder_desc *win, fsp_real (*st)[2],
                      const char *path)
{
    fsp_diag diag = { 0, 0, -1, "", "" };
    int pass, v, i, n = neutral->rows * neutral->cols;
    if (fsp_scan_copy(shape, neutral) != FSP_OK) {
        tool_error("%s: the shape's grid does not fit", path);
        return -1;
    }
    nm->has_texcoords = 1;
    for (pass = 0; pass < 2; pass++) {
        fsp_result r;
        for (v = 0; v < nm->nvertices; v++) {
            nm->texcoords[v][0] = sm->positions[v][pass ? 2 : 0] - nm->positions[v][pass ? 2 : 0];
            nm->texcoords[v][1] = pass ? 0 : sm->positions[v][1] - nm->positions[v][1];
        }
        r = fsp_scan_from_mesh(tmp, st, nm, win, &diag);
        if (r != FSP_OK) {
            tool_report(path, r, &diag);
            return -1;
        }
        for (i = 0; i < n; i++)
            if (shape->valid[i]) {
                shape->xyz[i][pass ? 2 : 0] += st[i][0];
                if (!pass)
                    shape->xyz[i][1] += st[i][1];
            }
    }
    nm->has_texcoords = 0;
    return 0;
}

typedef struct cp_mag {
    int row, col;
    fsp_real mag;
} cp_mag;

static int by_magnitude(const void *a, const void *b)
{
    fsp_real x = ((const cp_mag *)a)->mag, y = ((const cp_mag *)b)->mag;
    return x > y ? -1 : x < y;
}

/* The AU `id` from the control-point displacements d (frame units). */
static void make_au(fsp_au *au, const char *id, fsp_real d[FSP_MASK_ROWS][FSP_MASK_COLS][3],
                    const fsp_au_table *names)
{
    static cp_mag order[FSP_MASK_CPS];
    int side = fsp_au_id_side(id, strlen(id)), r, c, n = 0, k, known = fsp_au_find(names, id);
    fsp_real mx = 0;
    if (known < 0) {
        /* the name of the bilateral AU for a half, or of a half for the bilateral AU */
        char other[FSP_AU_ID_MAX + 1];
        size_t len = strlen(id);
        if (side == 'B')
            snprintf(other, sizeof other, "%sL", id);
        else
            snprintf(other, sizeof other, "%.*s", (int)(len - 1), id);
        known = fsp_au_find(names, other);
    }
    memset(au, 0, sizeof *au);
    snprintf(au->id, sizeof au->id, "%s", id);
    snprintf(au->name, sizeof au->name, "%s", known >= 0 ? names->au[known].name : "learned");
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++) {
            if ((side == 'L' && c < FSP_MASK_COLS / 2) || (side == 'R' && c >= FSP_MASK_COLS / 2))
                continue;
            order[n].row = r;
            order[n].col = c;
            order[n].mag = sqrt(d[r][c][0] * d[r][c][0] + d[r][c][1] * d[r][c][1] + d[r][c][2] * d[r][c][2]);
            if (order[n].mag > mx)
                mx = order[n].mag;
            n++;
        }
    qsort(order, (size_t)n, sizeof order[0], by_magnitude);
    for (k = 0; k < n && k < FSP_AU_CP_MAX; k++) {
        fsp_au_cp *cp;
        if (!(order[k].mag >= LEARN_KEEP_FRACTION * mx) || !(order[k].mag > 0))
            break;
        cp = &au->cp[au->ncp++];
        cp->row = order[k].row;
        cp->col = order[k].col;
        memcpy(cp->d, d[cp->row][cp->col], sizeof cp->d);
    }
}

/* 1 when every AU an expression of `from` uses exists in `t` (directly or by halves). */
static int expr_resolves(const fsp_expr *e, const fsp_au_table *t)
{
    int k;
    for (k = 0; k < e->nuse; k++) {
        fsp_au_weights w;
        fsp_au_weights_clear(&w);
        if (fsp_au_weights_add(&w, t, e->use[k].id, 1.0) != FSP_OK)
            return 0;
    }
    return 1;
}

typedef struct membuf {
    char *data;
    size_t len, cap;
} membuf;

static int mem_sink(void *user, const char *data, size_t len)
{
    membuf *m = user;
    if (m->len + len > m->cap) {
        size_t cap = 2 * (m->len + len) + 4096;
        char *p = realloc(m->data, cap);
        if (!p)
            return -1;
        m->data = p;
        m->cap = cap;
    }
    memcpy(m->data + m->len, data, len);
    m->len += len;
    return 0;
}

static fsp_result write_table(const void *o, fsp_sink_fn s, void *u)
{
    return fsp_au_table_write(o, s, u);
}

int cmd_au_learn(int argc, char **argv)
{
    fsp_scan *full = NULL, *neutral = NULL, *shape = NULL, *tmp = NULL;
    fsp_params *params = NULL;
    static fsp_mask mask_neutral, fit_s;
    static fsp_au_table table, defaults, check;
    static fsp_real d[FSP_MASK_ROWS][FSP_MASK_COLS][3];
    learn_opts o;
    fsp_mesh nm, sm;
    fsp_cylinder_desc win;
    fsp_landmarks lm, lm_win;
    fsp_frame frame;
    fsp_diag diag = { 0, 0, -1, "", "" };
    fsp_result r;
    fsp_real(*disp)[2] = NULL;
    membuf text = { NULL, 0, 0 };
    int st = parse_args(&o, argc, argv), k, i, rc = TOOL_EXIT_FAIL;
    if (st >= 100)
        return st - 100;
    if (st)
        return usage(stderr);
    memset(&sm, 0, sizeof sm);
    if (fsp_au_table_default(&defaults) != FSP_OK || load_mesh(&nm, o.neutral) != 0)
        return TOOL_EXIT_FAIL;
    {
        int rows = o.cyl.rows ? o.cyl.rows : 200, cols = o.cyl.cols ? o.cyl.cols : 200;
        if (!(full = tool_scan_new(rows, cols)) || !(neutral = tool_scan_new(rows, cols)) ||
            !(shape = tool_scan_new(rows, cols)) || !(tmp = tool_scan_new(rows, cols)) ||
            !(params = tool_params_new(rows, cols)))
            goto done;
    }
    r = fsp_scan_from_mesh(full, NULL, &nm, &o.cyl, &diag);
    if (r != FSP_OK) {
        tool_report(o.neutral, r, &diag);
        goto done;
    }
    if (tool_load_landmarks(&lm, o.landmarks) != 0)
        goto done;
    r = fsp_landmarks_check(&lm, full->rows, full->cols, &diag);
    if (r != FSP_OK) {
        tool_report(o.landmarks, r, &diag);
        goto done;
    }
    if (face_window(&win, &lm_win, full, &lm, &o) != 0)
        goto done;
    r = fsp_scan_from_mesh(neutral, NULL, &nm, &win, &diag);
    if (r == FSP_OK)
        r = fsp_param_pinned(params, neutral, &lm_win, &diag);
    if (r != FSP_OK) {
        tool_report(o.neutral, r, &diag);
        goto done;
    }
    if (fit_mask(&mask_neutral, neutral, params, &o, o.neutral) != 0)
        goto done;
    if (fsp_facs_frame(&frame, &mask_neutral) != FSP_OK) {
        tool_error("%s: the fitted mask's characteristic points span no face frame", o.neutral);
        goto done;
    }
    disp = malloc(sizeof *disp * (size_t)(neutral->rows * neutral->cols));
    nm.texcoords = malloc(sizeof *nm.texcoords * (size_t)nm.nvertices);
    if (!disp || !nm.texcoords) {
        tool_error("out of memory");
        goto done;
    }
    memset(&table, 0, sizeof table);
    printf("%s: %d x %d face window, %d valid samples, eye distance %.4g\n", o.neutral, neutral->rows,
           neutral->cols, fsp_scan_count_valid(neutral), frame.unit);
    for (k = 0; k < o.nshapes; k++) {
        fsp_real mx = 0;
        int r0, c0;
        if (load_mesh(&sm, o.path[k]) != 0)
            goto done;
        if (sm.nvertices != nm.nvertices) {
            tool_error("%s: %d vertices, the neutral %s has %d (a blend shape moves the neutral's vertices)",
                       o.path[k], sm.nvertices, o.neutral, nm.nvertices);
            goto done;
        }
        if (shape_scan(shape, tmp, neutral, &nm, &sm, &win, disp, o.path[k]) != 0)
            goto done;
        free_mesh(&sm);
        if (fit_mask(&fit_s, shape, params, &o, o.path[k]) != 0)
            goto done;
        for (r0 = 0; r0 < FSP_MASK_ROWS; r0++)
            for (c0 = 0; c0 < FSP_MASK_COLS; c0++) {
                fsp_real world[3];
                for (i = 0; i < 3; i++)
                    world[i] = fit_s.cp[r0][c0][i] - mask_neutral.cp[r0][c0][i];
                fsp_frame_vector_to_local(&frame, world, d[r0][c0]);
            }
        make_au(&table.au[table.nau], o.id[k], d, &defaults);
        for (i = 0; i < table.au[table.nau].ncp; i++) {
            const fsp_real *v = table.au[table.nau].cp[i].d;
            fsp_real m = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            mx = m > mx ? m : mx;
        }
        printf("AU %-4s %-22s %3d control points, largest %.4f units, from %s\n", o.id[k],
               table.au[table.nau].name, table.au[table.nau].ncp, mx, o.path[k]);
        table.nau++;
    }
    for (k = 0; k < defaults.nexpr; k++)
        if (expr_resolves(&defaults.expr[k], &table))
            table.expr[table.nexpr++] = defaults.expr[k];
    /* The table must read back (sides, duplicates, sizes): check before writing it. */
    if (fsp_au_table_write(&table, mem_sink, &text) != FSP_OK) {
        tool_error("out of memory");
        goto done;
    }
    r = fsp_au_table_read(&check, text.data, text.len, &diag);
    if (r != FSP_OK) {
        tool_error("%s: the learned table does not read back: %s: %s (%s)", o.out, diag.field,
                   diag.message, fsp_result_string(r));
        goto done;
    }
    if (tool_save(o.out, write_table, &table) != 0)
        goto done;
    rc = TOOL_EXIT_OK;
done:
    free(text.data);
    free(disp);
    free(full);
    free(neutral);
    free(shape);
    free(tmp);
    free(params);
    free_mesh(&sm);
    free_mesh(&nm);
    return rc;
}
