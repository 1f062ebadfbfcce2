/* tools/features/import.c — mesh files to range grids through the virtual scanner. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include <zlib.h>

#include "files.h"
#include "image.h"
#include "import.h"
#include "detect.h"
#include "tool.h"

/* Extensions are compared whatever their case (.OBJ, .Ply.GZ). */
static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), k = strlen(suffix);
    return n >= k && !strcasecmp(s + n - k, suffix);
}

int tool_is_mesh_path(const char *p)
{
    return ends_with(p, ".obj") || ends_with(p, ".ply") || ends_with(p, ".vtk") ||
           ends_with(p, ".obj.gz") || ends_with(p, ".ply.gz") || ends_with(p, ".vtk.gz");
}

/* Inflates a gzip file read whole into a buffer, growing it up to TOOL_MAX_MESH_TEXT bytes
 * of output: a small file that inflates to more (a zip bomb) is refused when it gets there. */
static char *read_gz(const char *path, size_t *len)
{
    size_t zlen, cap = 1 << 20, n = 0;
    char *z = tool_read_file(path, &zlen), *out;
    z_stream s;
    int rc;
    if (!z)
        return NULL;
    memset(&s, 0, sizeof s);
    if (inflateInit2(&s, 15 + 16) != Z_OK) { /* 15 + 16: gzip header */
        tool_error("%s: cannot start zlib", path);
        free(z);
        return NULL;
    }
    out = malloc(cap + 1);
    s.next_in = (unsigned char *)z;
    s.avail_in = (uInt)(zlen < 0x7fffffffu ? zlen : 0x7fffffffu);
    for (;;) {
        if (!out) {
            tool_error("%s: out of memory", path);
            goto fail;
        }
        s.next_out = (unsigned char *)out + n;
        s.avail_out = (uInt)(cap - n);
        rc = inflate(&s, Z_NO_FLUSH);
        n = cap - s.avail_out;
        if (rc == Z_STREAM_END) {
            /* What follows a member is, as gzip -d takes it, another member (go on with it)
             * or zero bytes of padding (ignored); anything else is refused. */
            size_t k, left = s.avail_in;
            for (k = 0; k < left && s.next_in[k] == 0; k++)
                ;
            if (k == left)
                break;
            if (k > 0 || left < 2 || s.next_in[0] != 0x1f || s.next_in[1] != 0x8b) {
                tool_error("%s: byte %zu, after the gzip data, is neither another gzip member nor "
                           "zero padding", path, zlen - left + k);
                goto fail;
            }
            inflateReset(&s);
            continue;
        }
        if (rc != Z_OK && rc != Z_BUF_ERROR) {
            tool_error("%s: not a valid gzip file (%s)", path, s.msg ? s.msg : "zlib error");
            goto fail;
        }
        if (rc == Z_BUF_ERROR && s.avail_in == 0 && s.avail_out > 0) {
            tool_error("%s: the gzip data ends early", path);
            goto fail;
        }
        if (s.avail_out == 0) {
            char *nb;
            if (cap >= TOOL_MAX_MESH_TEXT) {
                tool_error("%s: inflates to more than the %zu MiB of text a mesh may hold", path,
                           TOOL_MAX_MESH_TEXT >> 20);
                goto fail;
            }
            cap = cap * 2 > TOOL_MAX_MESH_TEXT ? TOOL_MAX_MESH_TEXT : cap * 2;
            nb = realloc(out, cap + 1);
            if (!nb)
                free(out);
            out = nb;
        }
    }
    inflateEnd(&s);
    free(z);
    out[n] = '\0';
    *len = n;
    return out;
fail:
    inflateEnd(&s);
    free(z);
    free(out);
    return NULL;
}

/* Reads a mesh; with keep, its text stays in *keep (*keep_len bytes) for the caller to
 * free (the OBJ's material statements are read from it). */
static int load_mesh(fsp_mesh *m, const char *path, char **keep, size_t *keep_len)
{
    size_t len;
    int gz = ends_with(path, ".gz");
    char base[4096];
    char *buf;
    fsp_diag diag = { 0, 0, -1, "", "" };
    fsp_result r;
    int vtk, ply;
    fsp_result (*read)(fsp_mesh *, const char *, size_t, fsp_diag *);
    snprintf(base, sizeof base, "%.*s", (int)(strlen(path) - (gz ? 3 : 0)), path);
    vtk = ends_with(base, ".vtk");
    ply = ends_with(base, ".ply");
    read = vtk ? fsp_mesh_read_vtk : ply ? fsp_mesh_read_ply : fsp_mesh_read_obj;
    memset(m, 0, sizeof *m);
    if (keep)
        *keep = NULL;
    if (!vtk && !ply && !ends_with(base, ".obj")) {
        tool_error("%s: unknown mesh format (expected .obj, .ply or .vtk, optionally .gz)", path);
        return -1;
    }
    buf = gz ? read_gz(path, &len) : tool_read_file_max(path, &len, TOOL_MAX_MESH_TEXT);
    if (!buf)
        return -1;
    r = read(m, buf, len, &diag);
    if (r == FSP_OK && (m->nvertices > TOOL_MAX_MESH_VERTICES || m->nvt > TOOL_MAX_MESH_VERTICES ||
                        m->ntriangles > TOOL_MAX_MESH_TRIANGLES)) {
        tool_error("%s: %d vertices, %d texture coordinates, %d triangles: more than the %d "
                   "vertices (or texture coordinates) and %d triangles the tools read; "
                   "decimate the mesh", path, m->nvertices, m->nvt, m->ntriangles,
                   TOOL_MAX_MESH_VERTICES, TOOL_MAX_MESH_TRIANGLES);
        free(buf);
        memset(m, 0, sizeof *m);
        return -1;
    }
    if (r == FSP_OK) {
        int nv = m->nvertices, nt = m->ntriangles, nvt = m->nvt;
        m->max_vertices = nv;
        m->max_triangles = nt;
        m->max_vt = nvt;
        m->positions = malloc(sizeof *m->positions * (size_t)nv);
        m->texcoords = malloc(sizeof *m->texcoords * (size_t)nv);
        m->colors = malloc(sizeof *m->colors * (size_t)nv);
        m->triangles = malloc(sizeof *m->triangles * (size_t)(nt ? nt : 1));
        m->vt = nvt ? malloc(sizeof *m->vt * (size_t)nvt) : NULL;
        if (!m->positions || !m->texcoords || !m->colors || !m->triangles || (nvt && !m->vt)) {
            tool_error("%s: out of memory", path);
            free(buf);
            tool_free_mesh(m);
            return -1;
        }
        r = read(m, buf, len, &diag);
    }
    if (r != FSP_OK) {
        free(buf);
        tool_report(path, r, &diag);
        tool_free_mesh(m);
        return -1;
    }
    if (keep && !vtk && !ply) {
        *keep = buf;
        *keep_len = len;
    } else {
        free(buf);
    }
    return 0;
}

int tool_load_mesh(fsp_mesh *m, const char *path)
{
    return load_mesh(m, path, NULL, NULL);
}

void tool_free_mesh(fsp_mesh *m)
{
    free(m->positions);
    free(m->texcoords);
    free(m->colors);
    free(m->triangles);
    free(m->vt);
    m->positions = NULL;
    m->texcoords = NULL;
    m->colors = NULL;
    m->triangles = NULL;
    m->vt = NULL;
}

/* "R0:R1,C0:C1" with 0 <= R0 < R1 < rows, 0 <= C0 < C1 < cols. */
/* A decimal number at *p, digits only (no sign, no blank), then the character `end`. */
static int cell_number(const char **p, char end, int *out)
{
    long v = 0;
    const char *q = *p;
    if (*q < '0' || *q > '9')
        return -1;
    while (*q >= '0' && *q <= '9' && v < 100000)
        v = 10 * v + (*q++ - '0');
    if (*q != end)
        return -1;
    *out = (int)v;
    *p = end ? q + 1 : q;
    return 0;
}

/* R0:R1,C0:C1 exactly: digits and the two separators, no blanks anywhere. */
static int parse_cells(const char *s, tool_import_opts *o)
{
    int r0, r1, c0, c1;
    if (cell_number(&s, ':', &r0) || cell_number(&s, ',', &r1) || cell_number(&s, ':', &c0) ||
        cell_number(&s, '\0', &c1))
        return -1;
    if (r0 < 0 || r1 <= r0 || r1 >= TOOL_FULL_ROWS || c0 < 0 || c1 <= c0 || c1 >= TOOL_FULL_COLS)
        return -1;
    o->r0 = r0;
    o->r1 = r1;
    o->c0 = c0;
    o->c1 = c1;
    return 0;
}

int tool_import_option(tool_import_opts *o, int argc, char **argv, int *i)
{
    const char *a = argv[*i], *v = *i + 1 < argc ? argv[*i + 1] : NULL;
    long n;
    int d = tool_detect_option(argc, argv, i);
    if (d != 0)
        return d;
    if (!strcmp(a, "--rows") || !strcmp(a, "--cols")) {
        if (!v || tool_parse_int(v, 2, FSP_SCAN_MAX_ROWS, &n) != 0) {
            tool_error("%s: '%s' is not an integer in 2..%d", a, v ? v : "", FSP_SCAN_MAX_ROWS);
            return -1;
        }
        if (!strcmp(a, "--rows"))
            o->rows = (int)n;
        else
            o->cols = (int)n;
        ++*i;
        return 1;
    }
    if (!strcmp(a, "--no-material")) {
        o->no_material = 1;
        return 1;
    }
    if (!strcmp(a, "--texture")) {
        if (!v) {
            tool_error("--texture: expected an image file");
            return -1;
        }
        o->texture = v;
        ++*i;
        return 1;
    }
    if (!strcmp(a, "--region")) {
        if (v && !strcmp(v, "auto")) {
            o->region = TOOL_REGION_AUTO;
        } else if (v && !strcmp(v, "whole")) {
            o->region = TOOL_REGION_WHOLE;
        } else if (v && parse_cells(v, o) == 0) {
            o->region = TOOL_REGION_CELLS;
        } else {
            tool_error("--region: '%s' is not auto, whole or R0:R1,C0:C1 with "
                       "0 <= R0 < R1 < %d, 0 <= C0 < C1 < %d", v ? v : "", TOOL_FULL_ROWS,
                       TOOL_FULL_COLS);
            return -1;
        }
        ++*i;
        return 1;
    }
    if (!strcmp(a, "--axis")) {
        if (v && !strcmp(v, "auto")) {
            o->legacy = 1;
            o->cyl.axis_auto = 1;
            ++*i;
            return 1;
        }
        if (*i + 2 < argc && tool_parse_real(argv[*i + 1], &o->cyl.axis_x) == 0 &&
            tool_parse_real(argv[*i + 2], &o->cyl.axis_z) == 0) {
            o->legacy = 1;
            *i += 2;
            return 1;
        }
        tool_error("--axis: expected two numbers X Z, or auto");
        return -1;
    }
    return 0;
}

const char *tool_import_hint(const tool_import_opts *o, int mesh)
{
    if (!mesh || o->legacy)
        return "give --landmarks FILE.fsl with the points on the grid";
    switch (o->region) {
    case TOOL_REGION_AUTO:
        return "give --region R0:R1,C0:C1 around the face, or --landmarks FILE.fsl";
    case TOOL_REGION_WHOLE:
        return "give --region R0:R1,C0:C1 around the face, or --landmarks FILE.fsl with the "
               "points on the whole grid";
    default:
        return "give another --region R0:R1,C0:C1 around the face, or --landmarks FILE.fsl";
    }
}

int tool_detect_landmarks(fsp_landmarks *lm, const fsp_scan *scan, const char *what,
                          const char *hint)
{
    tool_detection d;
    if (tool_detect_hinted(&d, scan, &tool_detect_options, what, hint) != 0)
        return -1;
    *lm = d.found.lm;
    return 0;
}

/* The coarse grid the auto region looks for the points on: the front half of the head,
 * full height, at about the sample spacing of a 200 x 200 face window. */
#define COARSE_ROWS 240
#define COARSE_COLS 240

static int scan_or_report(fsp_scan *scan, fsp_real (*st)[2], const fsp_mesh *mesh,
                          const fsp_head_frame *f, const fsp_scan_window *w, int rows, int cols,
                          const char *path)
{
    fsp_diag diag = { 0, 0, -1, "", "" };
    fsp_result r = fsp_scanner_scan(scan, st, mesh, f, w, rows, cols, &diag);
    if (r != FSP_OK) {
        tool_report(path, r, &diag);
        return -1;
    }
    return 0;
}

/* The valid fraction of full-grid cells g0..g1 x h0..h1. */
static fsp_real valid_fraction(const fsp_scan *full, int g0, int g1, int h0, int h1)
{
    int g, h, n = 0, v = 0;
    for (g = g0; g <= g1; g++)
        for (h = h0; h <= h1; h++) {
            if (g < 0 || h < 0 || g >= full->rows || h >= full->cols)
                continue;
            n++;
            v += full->valid[g * full->cols + h] != 0;
        }
    return n ? (fsp_real)v / n : 0;
}

/* The emptiest of the knot-span-sized blocks along one side of the window a..b x c..d of
 * the full grid (side 0 top, 1 bottom, 2 the subject's right, 3 left). */
static fsp_real side_fill(const fsp_scan *full, int a, int b, int c, int d, int side)
{
    int sr = (b - a) / 10, sc = (d - c) / 13, k;
    fsp_real worst = 1;
    if (sr < 1)
        sr = 1;
    if (sc < 1)
        sc = 1;
    for (k = 0; k < (side < 2 ? 13 : 10); k++) {
        fsp_real v;
        if (side < 2) {
            int h0 = c + k * (d - c) / 13, g0 = side == 0 ? a : b - sr;
            v = valid_fraction(full, g0, g0 + sr, h0, h0 + sc);
        } else {
            int g0 = a + k * (b - a) / 10, h0 = side == 2 ? c : d - sc;
            v = valid_fraction(full, g0, g0 + sr, h0, h0 + sc);
        }
        if (v < worst)
            worst = v;
    }
    return worst;
}

/* A pre-cut scan's outline is rarely a rectangle: the clipped window's border may hold
 * little, and the mask's border control points (each supported by a few knot spans of a
 * tenth of the height by a thirteenth of the width) then have hardly any data and swing
 * wildly. While a span-sized block along a side is less than 60 % valid, the side with
 * the emptiest block moves in by one cell of the full grid (at most to half the window).
 * A window whose border is filled (a whole head) stays as it is. */
static void shrink_to_filled_border(fsp_scan_window *w, const fsp_scan *full,
                                    const fsp_scan_window *grid)
{
    fsp_real r0, r1, c0, c1, rows0, cols0;
    int it;
    fsp_scan_window_to_grid(grid, full->rows, full->cols, w->y_top, w->theta0, &r0, &c0);
    fsp_scan_window_to_grid(grid, full->rows, full->cols, w->y_bottom, w->theta1, &r1, &c1);
    rows0 = r1 - r0;
    cols0 = c1 - c0;
    for (it = 0; it < 1024; it++) {
        int a = (int)ceil(r0 - 1e-6), b = (int)floor(r1 + 1e-6), c = (int)ceil(c0 - 1e-6);
        int d = (int)floor(c1 + 1e-6), k, worst = -1;
        fsp_real fw = 0.6;
        for (k = 0; k < 4; k++) {
            fsp_real v = side_fill(full, a, b, c, d, k);
            if (v < fw) {
                fw = v;
                worst = k;
            }
        }
        if (worst < 0 || r1 - r0 < 0.5 * rows0 || c1 - c0 < 0.5 * cols0)
            break;
        if (worst == 0)
            r0 += 1;
        else if (worst == 1)
            r1 -= 1;
        else if (worst == 2)
            c0 += 1;
        else
            c1 -= 1;
    }
    fsp_scan_window_from_grid(grid, full->rows, full->cols, r0, c0, &w->y_top, &w->theta0);
    fsp_scan_window_from_grid(grid, full->rows, full->cols, r1, c1, &w->y_bottom, &w->theta1);
}

/* Steps the caller's bar to stage k of the import. */
static void stage(const tool_import_opts *o, int k, const char *what)
{
    if (o->progress)
        tool_progress_step(o->progress, o->progress_at + k, what);
}

/* Turns the head frame about its axis by yaw degrees towards its x (the subject's left). */
static void frame_turn(fsp_head_frame *f, double yaw)
{
    double a = yaw * 3.14159265358979323846 / 180, z[3], x[3];
    int k;
    for (k = 0; k < 3; k++)
        z[k] = cos(a) * f->z[k] + sin(a) * f->x[k];
    x[0] = f->y[1] * z[2] - f->y[2] * z[1];
    x[1] = f->y[2] * z[0] - f->y[0] * z[2];
    x[2] = f->y[0] * z[1] - f->y[1] * z[0];
    for (k = 0; k < 3; k++) {
        f->z[k] = z[k];
        f->x[k] = x[k];
    }
}

/* Tilts the head frame about its x by pitch degrees, z towards its y (the face looking up). */
static void frame_tilt(fsp_head_frame *f, double pitch)
{
    double a = pitch * 3.14159265358979323846 / 180, z[3], y[3];
    int k;
    for (k = 0; k < 3; k++) {
        z[k] = cos(a) * f->z[k] + sin(a) * f->y[k];
        y[k] = cos(a) * f->y[k] - sin(a) * f->z[k];
    }
    for (k = 0; k < 3; k++) {
        f->z[k] = z[k];
        f->y[k] = y[k];
    }
}

/* The head's own axis, below which a bust's shoulders and chest begin: the vertices from
 * half an eye distance below the chin (the 68 points' 8) up. A neck is longer than that,
 * so the band holds the head and the top of the neck and none of the shoulders, whose
 * vertices, far out from the head, would pull a circle fit of every vertex away from the
 * head (a bust's axis by 0.26 eye distances, behind the head's). */
#define HEAD_BAND_BELOW_CHIN 0.5
/* An axis moved less than this (eye distances, 3 mm on an adult) is left where it is. */
#define AXIS_MOVE_MIN 0.05

/* 1 when the head band of dlib's points `det` (on a grid scanned in frame f) puts the
 * head's axis more than AXIS_MOVE_MIN from f's, with that frame in *out; else 0. */
static int head_axis(fsp_head_frame *out, const tool_detection *det, const fsp_head_frame *f,
                     const fsp_mesh *mesh)
{
    double er[3] = { 0, 0, 0 }, el[3] = { 0, 0, 0 }, iod = 0, lift = 0, move = 0, d;
    fsp_head_frame g = *f;
    int k, j;
    if (!det->has68)
        return 0;
    for (k = 0; k < 6; k++)
        for (j = 0; j < 3; j++) {
            er[j] += det->p68[36 + k][2 + j] / 6;
            el[j] += det->p68[42 + k][2 + j] / 6;
        }
    for (j = 0; j < 3; j++) {
        iod += (el[j] - er[j]) * (el[j] - er[j]);
        lift += f->origin[j] * f->y[j];
    }
    iod = sqrt(iod);
    /* the grid's heights are from the origin; the band's along y from the mesh's zero */
    if (!(iod > 0) || fsp_head_frame_centre(&g, mesh, det->p68[8][3] - HEAD_BAND_BELOW_CHIN * iod + lift,
                                            HUGE_VAL, NULL) != FSP_OK)
        return 0;
    for (j = 0; j < 3; j++) {
        d = g.origin[j] - f->origin[j];
        move += d * d;
    }
    d = 0;
    for (j = 0; j < 3; j++)
        d += (g.origin[j] - f->origin[j]) * f->y[j];
    move = sqrt(fmax(0, move - d * d));
    if (!(move > AXIS_MOVE_MIN * iod))
        return 0;
    *out = g;
    return 1;
}

/* Lines up the face whose lean in the frame's (y, z) plane gives the face's pitch: from
 * the mean of the 68 points first..last to the mean of first2..last2, and the lean of
 * that line on an upright head (degrees, atan2(dz, dy): positive when its top is further
 * in front). The leans are the means of dlib's points on 14 ICT-FaceKit random
 * identities upright in their mesh's axes (train00, 01, 03, 04, 06, 07, 09, 10, 11, 12,
 * 14, 15, 18, 19, the import's first quick view of each), whose spread is 1.9 to 4.0
 * degrees a line. Mouth to eyes, nose base to bridge, chin to bridge, nose tip to
 * bridge, nostrils to eyes. Those heads are among the twenty the benchmarks report, so
 * they were measured again on 24 heads drawn afresh from the model's five shared modes
 * (`sh tools/data/pitch_leans.sh ../shared/data 24 20261225`): -12.42, -10.85, 4.12,
 * -34.14, -22.36, PITCH_MIN 3.33. With those, every one of the twenty random identities'
 * rows but train07's comes out the same to the digit (docs/landmarks.md), and the pitched
 * bust at +12 degrees stops 4.5 degrees short (its second pass reads 1.8 degrees, under
 * 3.33), so these stay. */
static const struct {
    int first, last, first2, last2;
    double upright;
} pitch_lines[] = {
    { 48, 67, 36, 47, -11.61 }, { 33, 33, 27, 27, -11.39 }, { 8, 8, 27, 27, 4.94 },
    { 30, 30, 27, 27, -34.43 }, { 31, 35, 36, 47, -22.08 },
};
#define PITCH_LINES ((int)(sizeof pitch_lines / sizeof pitch_lines[0]))
/* A pitch of less than this (degrees) is the frame's to keep: twice the spread of the
 * estimate over the upright identities above (1.95 degrees), so that an upright head's
 * own build does not tilt its frame. */
#define PITCH_MIN 4.0

/* The mean xyz of the 68 points first..last into p; nonzero when one of them saw into an
 * opening (filled68). */
static int points_mean(const tool_detection *det, int first, int last, double p[3])
{
    int a, q, bad = 0;
    p[0] = p[1] = p[2] = 0;
    for (a = first; a <= last; a++) {
        bad |= det->filled68[a];
        for (q = 0; q < 3; q++)
            p[q] += det->p68[a][2 + q] / (last - first + 1);
    }
    return bad;
}

/* The face's pitch from dlib's points in the grid's frame (degrees; positive: the face
 * looks up from the frame's z, the sense of frame_tilt): the median, over the lines of
 * pitch_lines whose points the view saw on the surface, of how far each leans back from
 * an upright head's. A line with a point in an opening (an eye modelled as a hole: its
 * depth is the rim's, spanned across) is left out, and the median outvotes one line an
 * expression moves (a smile takes the mouth back, an open jaw the chin). 0 when no line
 * is left. With $FACERENDER_PITCH set and not empty, each line's lean before the upright
 * one is taken off goes to stderr ("pitch: leans" and five values, "-" for a line left
 * out): what tools/data/pitch_leans.sh measures the table with. */
static double points_pitch(const tool_detection *det)
{
    double lean[PITCH_LINES], t;
    int n = 0, k, j, m;
    const char *env = getenv("FACERENDER_PITCH");
    int trace = env && *env;
    if (trace)
        fputs("pitch: leans", stderr);
    for (k = 0; k < PITCH_LINES; k++) {
        double lo[3], hi[3];
        int bad = points_mean(det, pitch_lines[k].first, pitch_lines[k].last, lo);
        bad |= points_mean(det, pitch_lines[k].first2, pitch_lines[k].last2, hi);
        if (bad || !(hi[1] - lo[1] > 0)) {
            if (trace)
                fputs(" -", stderr);
            continue;
        }
        t = atan2(hi[2] - lo[2], hi[1] - lo[1]) * 180 / 3.14159265358979323846;
        if (trace)
            fprintf(stderr, " %.3f", t);
        t -= pitch_lines[k].upright;
        for (j = n; j > 0 && lean[j - 1] > t; j--) /* insertion: a handful of values */
            lean[j] = lean[j - 1];
        lean[j] = t;
        n++;
    }
    if (trace)
        fputc('\n', stderr);
    if (n == 0)
        return 0;
    m = n / 2;
    /* leaning forward is looking down: the tilt's opposite sense */
    return -(n % 2 ? lean[m] : 0.5 * (lean[m - 1] + lean[m]));
}

/* Where the face detector finds the face turned from the frame's z (dlib's points'
 * mirror plane; the symmetry of the head's outline can put z behind the head) or pitched
 * (the points' lines up the face), the frame is turned and tilted to face it; where the
 * points show the head's own axis away from the frame's (a bust's shoulders pulled it:
 * head_axis), the axis is moved there; and the full turn is scanned again. Turns of less
 * than 3 degrees, tilts of less than PITCH_MIN and moves of less than AXIS_MOVE_MIN stay;
 * at most two scans again. 0, or -1 after a message. */
static int face_the_face(tool_import_info *info, tool_detection *det, fsp_scan *full, const fsp_mesh *mesh,
                         const char *path)
{
    tool_detect_opts quick = tool_detect_options;
    int pass, rc;
    /* the direction alone: one view, of every other sample (a quarter of the triangles) */
    fsp_scan *half = tool_scan_new(TOOL_FULL_ROWS / 2, TOOL_FULL_COLS / 2);
    if (!half) {
        tool_error("out of memory");
        return -1;
    }
    quick.quick = 1;
    quick.overlay = NULL;
    quick.refine = 0;
    for (pass = 0;; pass++) {
        double yaw = 0, pitch = 0;
        fsp_head_frame moved;
        int r, c, q, recentre = 0;
        for (r = 0; r < half->rows; r++)
            for (c = 0; c < half->cols; c++) {
                int i = r * half->cols + c, j = 2 * r * full->cols + 2 * c;
                half->valid[i] = full->valid[j];
                for (q = 0; q < 3; q++)
                    half->xyz[i][q] = full->xyz[j][q];
            }
        rc = tool_detect_hinted(det, half, &quick, path,
                                "give --region whole or R0:R1,C0:C1 to choose the window "
                                "(fit and au learn: and --landmarks FILE.fsl)");
        if (rc == 0 && det->used == TOOL_DETECTOR_DLIB) {
            /* the turn from the grid's front; once the face is in front, its pitch from
             * the points' lines up the face. The grid is scanned in the head frame, so
             * the points are in the frame's own (x, y, z): the tilt still to go from the
             * frame as it now stands (not from the mesh's up, which a frame tilted in an
             * earlier pass no longer has) */
            yaw = det->yaw;
            if (fabs(yaw) < 3)
                pitch = points_pitch(det);
            recentre = head_axis(&moved, det, &info->frame, mesh);
        }
        if (rc != 0 || det->used != TOOL_DETECTOR_DLIB || pass == 2 ||
            (!recentre && fabs(yaw) < 3 && fabs(pitch) < PITCH_MIN)) {
            free(half);
            return rc;
        }
        /* the head's own axis first: the turn and the tilt keep the origin */
        if (recentre)
            info->frame = moved;
        if (fabs(yaw) >= 3)
            frame_turn(&info->frame, yaw);
        else if (fabs(pitch) >= PITCH_MIN)
            frame_tilt(&info->frame, pitch);
        if (fsp_scanner_full_window(&info->full, mesh, &info->frame, TOOL_FULL_COLS) != FSP_OK ||
            scan_or_report(full, NULL, mesh, &info->frame, &info->full, TOOL_FULL_ROWS, TOOL_FULL_COLS,
                           path) != 0) {
            free(half);
            return -1;
        }
    }
}

/* The head frame, the full window, and the window the options ask for. */
static int find_window(tool_import_info *info, const fsp_mesh *mesh, const tool_import_opts *o,
                       const char *path)
{
    fsp_diag diag = { 0, 0, -1, "", "" };
    fsp_scan *full = NULL, *coarse = NULL;
    size_t wsize = fsp_head_frame_work_size(NULL);
    void *work = malloc(wsize);
    fsp_result r;
    fsp_scan_window w;
    int rc = -1;
    if (!work) {
        tool_error("out of memory");
        return -1;
    }
    stage(o, 1, "import: head frame   ");
    r = fsp_head_frame_find(&info->frame, mesh, NULL, work, wsize, &diag);
    free(work);
    tool_time_mark("import: head frame");
    if (r != FSP_OK) {
        tool_report(path, r, &diag);
        return -1;
    }
    if (fsp_scanner_full_window(&info->full, mesh, &info->frame, TOOL_FULL_COLS) != FSP_OK) {
        tool_error("%s: the mesh has no height along its axis", path);
        return -1;
    }
    stage(o, 2, "import: full turn    ");
    if (!(full = tool_scan_new(TOOL_FULL_ROWS, TOOL_FULL_COLS)) ||
        scan_or_report(full, NULL, mesh, &info->frame, &info->full, TOOL_FULL_ROWS,
                       TOOL_FULL_COLS, path) != 0)
        goto done;
    tool_time_mark("import: full turn");
    w = info->full;
    if (o->region == TOOL_REGION_CELLS) {
        fsp_scan_window_cells(&w, &info->full, TOOL_FULL_ROWS, TOOL_FULL_COLS, o->r0, o->r1,
                              o->c0, o->c1);
    } else if (o->region == TOOL_REGION_AUTO) {
        fsp_scan_window front;
        tool_detection det, cdet;
        tool_detect_opts coarse_opts;
        int guided = 0;
        if (tool_detect_would_use_dlib(&tool_detect_options)) {
            /* dlib sees the whole turn from any side: the frame is first turned to face
             * the points it finds there; the window then comes from the points found on
             * the front half at the coarse grid's finer spacing, as without dlib (their
             * view the one the whole turn's points give) */
            if (face_the_face(info, &det, full, mesh, path) != 0)
                goto done;
            guided = 1;
            tool_time_mark("import: faced");
        }
        front = info->full;
        stage(o, 3, "import: face region  ");
        front.theta0 = -1.5707963267948966;
        front.theta1 = 1.5707963267948966;
        if (fsp_scan_window_clip(&front, full, &info->full) != FSP_OK) {
            tool_error("%s: nothing was scanned in front of the face", path);
            goto done;
        }
        if (!(coarse = tool_scan_new(COARSE_ROWS, COARSE_COLS)) ||
            scan_or_report(coarse, NULL, mesh, &info->frame, &front, COARSE_ROWS, COARSE_COLS,
                           path) != 0)
            goto done;
        tool_time_mark("import: coarse grid");
        tool_detect_guide(guided ? &det : NULL, coarse);
        /* the coarse points place the window and guide the final grid's view: one
         * picture is enough (the median of several is taken on the final grid) */
        coarse_opts = tool_detect_options;
        coarse_opts.one_view = 1;
        coarse_opts.refine = 0; /* the window from dlib's own points; --refine-points: the final grid's */
        if (tool_detect_hinted(&cdet, coarse, &coarse_opts, path,
                               "give --region whole or R0:R1,C0:C1 to choose the window "
                               "(fit and au learn: and --landmarks FILE.fsl)") != 0)
            goto done;
        tool_time_mark("import: coarse points");
        info->coarse_lm = cdet.found.lm;
        info->have_landmarks = 1;
        info->coarse_det = cdet;
        info->coarse_window = front;
        info->coarse_rows = COARSE_ROWS;
        info->coarse_cols = COARSE_COLS;
        r = fsp_scan_window_from_landmarks(&w, coarse, &front, &info->coarse_lm, &diag);
        if (r != FSP_OK) {
            tool_report(path, r, &diag);
            goto done;
        }
    }
    if (fsp_scan_window_clip(&w, full, &info->full) != FSP_OK) {
        tool_error("%s: the region holds no scanned sample", path);
        goto done;
    }
    if (o->region != TOOL_REGION_CELLS)
        shrink_to_filled_border(&w, full, &info->full);
    info->window = w;
    rc = 0;
done:
    free(full);
    free(coarse);
    return rc;
}

int tool_mouth_open(const tool_detection *d, double *eye_out, double *gap_out)
{
    fsp_real eye = 0, gap = 0, dn = 0;
    int k, q;
    if (!d || !d->has68 || d->used != TOOL_DETECTOR_DLIB)
        return 0;
    for (q = 0; q < 3; q++) {
        fsp_real a = 0, b = 0;
        for (k = 0; k < 6; k++) {
            a += d->p68[36 + k][2 + q] / 6;
            b += d->p68[42 + k][2 + q] / 6;
        }
        eye += (a - b) * (a - b);
    }
    eye = sqrt(eye);
    /* How far apart the inner lips are across the view (not along it: an inner lip point
     * on a slit between closed lips can take the depth of the teeth behind it). */
    for (q = 0; q < 3; q++)
        dn += d->view_dir[q] * d->view_dir[q];
    dn = sqrt(dn);
    if (!(dn > 0))
        return 0;
    for (k = 0; k < 3; k++) {
        fsp_real v[3], along = 0, g2 = 0;
        for (q = 0; q < 3; q++) {
            v[q] = d->p68[61 + k][2 + q] - d->p68[67 - k][2 + q];
            along += v[q] * d->view_dir[q] / dn;
        }
        for (q = 0; q < 3; q++)
            g2 += (v[q] - along * d->view_dir[q] / dn) * (v[q] - along * d->view_dir[q] / dn);
        gap += sqrt(g2) / 3;
    }
    if (eye_out)
        *eye_out = eye;
    if (gap_out)
        *gap_out = gap;
    return gap >= TOOL_MOUTH_OPEN * eye;
}

/* Leaves out of the final grid `scan` (rows x cols over info->window) the samples seen
 * through an open mouth (fsp_scan_cut_cavity): inside the outline of the lips, the 68
 * points 48-59 the coarse grid's detection found (carried to this grid by their height
 * and angle: both grids are scanned in the same head frame, so their points' xyz hold
 * here), and more than TOOL_CAVITY_BEHIND eye distances behind it along the direction
 * the points were seen from. The outer outline, not the inner lips 60-67: the depth tells
 * the lips from what lies behind them, the outline only bounds where to look, and an
 * open mouth's inner lip points are the 68 points' least sure (they can lie on the
 * teeth). A mouth whose inner lips (61-63 against 67-65) lie less than TOOL_MOUTH_OPEN
 * apart across the view is closed and keeps every sample. Without dlib's points (the
 * geometric detector) nothing is left out. */
static void cut_cavity(fsp_scan *scan, tool_import_info *info)
{
    const tool_detection *d = &info->coarse_det;
    fsp_real rim[12][5], eye = 0;
    int k, q;
    info->cavity = 0;
    info->mouth_open = 0;
    /* a closed mouth leaves nothing out */
    if (!info->have_landmarks || !tool_mouth_open(d, &eye, NULL))
        return;
    info->mouth_open = 1;
    for (k = 0; k < 12; k++) {
        fsp_real y, theta;
        fsp_scan_window_from_grid(&info->coarse_window, info->coarse_rows, info->coarse_cols,
                                  d->p68[48 + k][0], d->p68[48 + k][1], &y, &theta);
        fsp_scan_window_to_grid(&info->window, scan->rows, scan->cols, y, theta, &rim[k][0], &rim[k][1]);
        for (q = 0; q < 3; q++)
            rim[k][2 + q] = d->p68[48 + k][2 + q];
    }
    /* a rim or direction that is not finite (no view direction): nothing left out */
    if (fsp_scan_cut_cavity(scan, &info->cavity, (const fsp_real(*)[5])rim, 12, d->view_dir,
                            TOOL_CAVITY_BEHIND * eye) != FSP_OK)
        info->cavity = 0;
}

/* ---- the OBJ's own material ---- */

/* "dir/" of path (empty for none) into out. */
static void folder_of(const char *path, char *out, size_t cap)
{
    const char *slash = strrchr(path, '/');
    snprintf(out, cap, "%.*s", slash ? (int)(slash - path + 1) : 0, path);
}

/* name (n bytes) relative to folder `dir` ("" or ending in '/'), or as given when absolute;
 * backslashes (a Windows exporter's) read as slashes. 0 when it exists as a readable file. */
static int locate(char *out, size_t cap, const char *dir, const char *name, size_t n)
{
    size_t k, at;
    int w = snprintf(out, cap, "%s", name[0] == '/' ? "" : dir);
    if (w < 0 || (size_t)w + n >= cap)
        return -1;
    at = (size_t)w;
    for (k = 0; k < n; k++)
        out[at + k] = name[k] == '\\' ? '/' : name[k];
    out[at + n] = '\0';
    return access(out, R_OK) == 0 ? 0 : -1;
}

/* The bar of the import in progress, cleared before a message. */
static struct tool_progress *g_bar;

/* Prints "NAME: warning: PATH:LINE: what". */
static void warn_at(const char *path, int line, const char *what)
{
    tool_progress_clear(g_bar);
    tool_error("warning: %s:%d: %s", path, line, what);
}

/* The most MTL names looked at (mtllib lines, or their words). */
#define MAX_LIB_NAMES 16

/* The image of the OBJ's material (see tool_import): 1 with info's texture, material and
 * mtl set; 0 when there is none (a warning printed for what is missing); -1 after an error
 * message. */
static int material_texture(tool_import_info *info, const char *obj, const char *buf, size_t len)
{
    fsp_diag diag = { 0, 0, -1, "", "" };
    fsp_obj_materials om;
    fsp_mtl_texture mt;
    fsp_result r;
    char objdir[4096], mtldir[4096], mtl[4096], what[4400], *text = NULL;
    const char *want = NULL;
    size_t want_len = 0, tlen = 0;
    fsp_text_span libs[MAX_LIB_NAMES];
    int k, want_line = 0, read_any = 0, nlib = 0;
    r = fsp_obj_read_materials(&om, buf, len, &diag);
    if (r != FSP_OK) {
        tool_report(obj, r, &diag);
        return -1;
    }
    if (om.nlibs == 0)
        return 0;
    if (om.most >= 0) {
        want = buf + om.material[om.most].off;
        want_len = om.material[om.most].len;
        want_line = om.material[om.most].line;
    }
    folder_of(obj, objdir, sizeof objdir);
    /* Each mtllib's rest of line is one name (which may hold spaces); when no such file
     * exists and it has spaces, unquoted, its words are the names (the format allows
     * several). */
    for (k = 0; k < om.nlibs && k < FSP_OBJ_MAX_LIBS && nlib < MAX_LIB_NAMES; k++) {
        const fsp_text_span *l = &om.lib[k];
        const char *p = buf + l->off, *e = p + l->len;
        int quoted = l->off > 0 && buf[l->off - 1] == '"'; /* one name, as written */
        if (quoted || locate(mtl, sizeof mtl, objdir, p, l->len) == 0 || !memchr(p, ' ', l->len)) {
            libs[nlib++] = *l;
            continue;
        }
        while (p < e && nlib < MAX_LIB_NAMES) {
            const char *q;
            while (p < e && (*p == ' ' || *p == '\t'))
                p++;
            for (q = p; q < e && *q != ' ' && *q != '\t'; q++)
                ;
            if (q > p) {
                libs[nlib].off = (size_t)(p - buf);
                libs[nlib].len = (size_t)(q - p);
                libs[nlib++].line = l->line;
            }
            p = q;
        }
    }
    for (k = 0; k < nlib; k++) {
        const fsp_text_span *lib = &libs[k];
        if (locate(mtl, sizeof mtl, objdir, buf + lib->off, lib->len) != 0) {
            snprintf(what, sizeof what, "mtllib: cannot read '%.*s' beside the OBJ; its "
                     "materials are not used (--texture IMAGE gives a colour)",
                     (int)(lib->len < 1000 ? lib->len : 1000), buf + lib->off);
            warn_at(obj, lib->line, what);
            continue;
        }
        if (!(text = tool_read_file_max(mtl, &tlen, TOOL_MAX_SMALL_FILE)))
            return -1;
        read_any = 1;
        r = fsp_mtl_find_texture(&mt, text, tlen, want, want_len, &diag);
        if (r != FSP_OK) {
            tool_report(mtl, r, &diag);
            free(text);
            return -1;
        }
        if (mt.unknown) {
            snprintf(what, sizeof what, "an unknown MTL statement, skipped (%d in all)", mt.unknown);
            warn_at(mtl, mt.unknown_line, what);
        }
        if (mt.material_line)
            break;
        free(text);
        text = NULL;
    }
    if (!text) {
        if (want && read_any) {
            snprintf(what, sizeof what, "usemtl: no material '%.*s' in its mtllib files; "
                     "imported without its colour", (int)(want_len < 200 ? want_len : 200), want);
            warn_at(obj, want_line, what);
        }
        return 0;
    }
    if (!mt.map.len) { /* a material without an image: nothing to colour with */
        free(text);
        return 0;
    }
    folder_of(mtl, mtldir, sizeof mtldir);
    if (locate(info->texture, sizeof info->texture, objdir, text + mt.map.off, mt.map.len) != 0 &&
        locate(info->texture, sizeof info->texture, mtldir, text + mt.map.off, mt.map.len) != 0) {
        snprintf(what, sizeof what, "map_Kd: cannot read '%.*s' beside the OBJ or the MTL; "
                 "imported without its colour (give --texture IMAGE)",
                 (int)(mt.map.len < 1000 ? mt.map.len : 1000), text + mt.map.off);
        warn_at(mtl, mt.map.line, what);
        info->texture[0] = '\0';
        free(text);
        return 0;
    }
    if (want)
        snprintf(info->material, sizeof info->material, "%.*s", (int)want_len, want);
    else
        info->material[0] = '\0';
    snprintf(info->mtl, sizeof info->mtl, "%s", mtl);
    free(text);
    return 1;
}

fsp_scan *tool_import(const char *path, const tool_import_opts *o, tool_import_info *info_out)
{
    tool_import_info info;
    fsp_mesh mesh;
    fsp_diag diag = { 0, 0, -1, "", "" };
    tool_image tex;
    fsp_scan *scan = NULL;
    fsp_real (*st)[2] = NULL;
    char *text = NULL;
    size_t tlen = 0;
    int rows = o->rows ? o->rows : 200, cols = o->cols ? o->cols : 200, i, ok = 0, have_tex = 0;
    memset(&info, 0, sizeof info);
    memset(&tex, 0, sizeof tex);
    tool_detect_guide(NULL, NULL);
    g_bar = o->progress;
    stage(o, 0, "import: reading      ");
    if (load_mesh(&mesh, path, o->texture || o->no_material ? NULL : &text, &tlen) != 0)
        return NULL;
    tool_time_mark("import: mesh read");
    /* The model loads on its own thread while the head frame and the first views are made
     * (it is done long before the first search); a mesh that does not read never pays for it. */
    if (!o->legacy && o->region == TOOL_REGION_AUTO)
        tool_detect_preload(&tool_detect_options);
    info.nvertices = mesh.nvertices;
    info.ntriangles = mesh.ntriangles;
    info.legacy = o->legacy;
    if (o->texture && !mesh.has_texcoords) {
        tool_error("%s: the mesh has no texture coordinates for --texture", path);
        goto done;
    }
    if (o->texture) {
        snprintf(info.texture, sizeof info.texture, "%s", o->texture);
        info.texture_source = TOOL_TEXTURE_OPTION;
    } else if (text) {
        int k = material_texture(&info, path, text, tlen);
        free(text);
        text = NULL;
        if (k < 0)
            goto done;
        if (k > 0 && !mesh.has_texcoords) {
            tool_progress_clear(g_bar);
            tool_error("warning: %s: the material's image %s is not used: the mesh has no "
                       "texture coordinates", path, info.texture);
            k = 0;
        }
        if (k > 0)
            info.texture_source = TOOL_TEXTURE_MATERIAL;
    }
    /* the views of the auto region are drawn with the colour where the mesh has one */
    if (!o->legacy && o->region == TOOL_REGION_AUTO)
        tool_detect_warm(&tool_detect_options, info.texture_source != TOOL_TEXTURE_NONE);
    if (info.texture_source != TOOL_TEXTURE_NONE) {
        if (tool_image_read(&tex, info.texture) != 0)
            goto done;
        have_tex = 1;
        info.texture_width = tex.width;
        info.texture_height = tex.height;
        info.texture_file_width = tex.file_width;
        info.texture_file_height = tex.file_height;
    }
    scan = tool_scan_new(rows, cols);
    st = malloc(sizeof *st * (size_t)rows * (size_t)cols);
    if (!scan || !st) {
        tool_error("out of memory");
        goto done;
    }
    if (o->legacy) {
        fsp_cylinder_desc d = o->cyl;
        fsp_result r;
        d.rows = rows;
        d.cols = cols;
        stage(o, 4, "import: grid         ");
        r = fsp_scan_from_mesh(scan, st, &mesh, &d, &diag);
        if (r != FSP_OK) {
            tool_report(path, r, &diag);
            goto done;
        }
    } else {
        if (find_window(&info, &mesh, o, path) != 0)
            goto done;
        stage(o, 4, "import: grid         ");
        if (scan_or_report(scan, st, &mesh, &info.frame, &info.window, rows, cols, path) != 0)
            goto done;
        cut_cavity(scan, &info);
    }
    tool_time_mark("import: grid");
    stage(o, 5, "import: colour       ");
    if (have_tex) {
        for (i = 0; i < scan->rows * scan->cols; i++)
            if (scan->valid[i])
                tool_image_sample(&tex, st[i][0], st[i][1], scan->rgb[i]);
        scan->has_color = 1;
    }
    stage(o, 6, "import: done         ");
    if (info.texture_source == TOOL_TEXTURE_MATERIAL && !o->quiet) {
        tool_progress_clear(o->progress);
        if (info.material[0])
            tool_error("%s: colour from %s (map_Kd of material '%s' in %s)", path, info.texture,
                       info.material, info.mtl);
        else
            tool_error("%s: colour from %s (map_Kd of %s)", path, info.texture, info.mtl);
    }
    ok = 1;
done:
    g_bar = NULL;
    free(text);
    if (have_tex)
        tool_image_free(&tex);
    free(st);
    tool_free_mesh(&mesh);
    if (!ok) {
        free(scan);
        return NULL;
    }
    /* the grid's own detection starts from the view the coarse grid's points gave */
    if (info.have_landmarks)
        tool_detect_guide(&info.coarse_det, scan);
    if (info_out)
        *info_out = info;
    return scan;
}
