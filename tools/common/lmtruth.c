/* tools/common/lmtruth.c — true characteristic points and errors along the surface. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "files.h"
#include "image.h"
#include "lmtruth.h"
#include "tool.h"

#define LMT_PI 3.14159265358979323846

static void free_mesh(fsp_mesh *m)
{
    free(m->positions);
    free(m->triangles);
    free(m->texcoords);
}

/* Reads an OBJ or (with vtk) a VTK mesh: positions, triangles, and texture coordinates
 * when with_st. */
static int load_mesh(fsp_mesh *m, const char *path, int vtk, int with_st)
{
    size_t len;
    char *buf = tool_read_file(path, &len);
    fsp_diag diag = { 0, 0, "", "" };
    fsp_result r;
    fsp_result (*read)(fsp_mesh *, const char *, size_t, fsp_diag *) = vtk ? fsp_mesh_read_vtk : fsp_mesh_read_obj;
    if (!buf)
        return -1;
    memset(m, 0, sizeof *m);
    r = read(m, buf, len, &diag);
    if (r == FSP_OK) {
        m->max_vertices = m->nvertices;
        m->max_triangles = m->ntriangles;
        m->positions = malloc(sizeof *m->positions * (size_t)m->nvertices);
        m->triangles = malloc(sizeof *m->triangles * (size_t)m->ntriangles);
        m->texcoords = with_st ? malloc(sizeof *m->texcoords * (size_t)m->nvertices) : NULL;
        if (!m->positions || !m->triangles || (with_st && !m->texcoords)) {
            tool_error("%s: out of memory", path);
            free_mesh(m);
            free(buf);
            return -1;
        }
        r = read(m, buf, len, &diag);
    }
    free(buf);
    if (r != FSP_OK) {
        tool_report(path, r, &diag);
        free_mesh(m);
        return -1;
    }
    return 0;
}

/* The 68 indices of idx_to_landmark_verts. */
static int read_indices(int idx[68], const char *path)
{
    size_t len;
    char *buf = tool_read_file(path, &len), *p, *end;
    int k;
    if (!buf)
        return -1;
    p = strstr(buf, "\"idx_to_landmark_verts\"");
    p = p ? strchr(p, '[') : NULL;
    for (k = 0; p && k < 68; k++) {
        long v = strtol(p + 1, &end, 10);
        if (end == p + 1 || v < 0)
            break;
        idx[k] = (int)v;
        p = end;
        while (*p == ' ' || *p == '\n' || *p == '\r' || *p == '\t')
            p++;
        if (*p != ',' && *p != ']')
            break;
    }
    free(buf);
    if (k < 68) {
        tool_error("%s: idx_to_landmark_verts does not hold 68 vertex indices", path);
        return -1;
    }
    return 0;
}

void lmtruth_grid_of_point(const fsp_scan *scan, const double p[3], double *row, double *col)
{
    /* Angles wrap around the middle of the scanned range. */
    double span = (scan->cols - 1) * scan->cylinder[3];
    double a = atan2(p[0], p[2]) - scan->cylinder[2] - 0.5 * span;
    while (a > LMT_PI)
        a -= 2 * LMT_PI;
    while (a <= -LMT_PI)
        a += 2 * LMT_PI;
    *row = (p[1] - scan->cylinder[0]) / scan->cylinder[1];
    *col = (a + 0.5 * span) / scan->cylinder[3];
}

int lmtruth_ict(fsp_scan *scan, lmtruth *truth, const char *mesh_path, const char *json_path,
                const fsp_cylinder_desc *desc)
{
    static const int groups[5][2] = { { 36, 41 }, { 42, 47 }, { 48, 48 }, { 54, 54 }, { 30, 30 } };
    fsp_mesh mesh;
    fsp_cylinder_desc d;
    fsp_diag diag = { 0, 0, "", "" };
    fsp_result r;
    int idx[68], g, k, j;
    if (read_indices(idx, json_path) != 0 || load_mesh(&mesh, mesh_path, 0, 0) != 0)
        return -1;
    memset(&d, 0, sizeof d);
    if (desc)
        d = *desc;
    r = fsp_scan_from_mesh(scan, NULL, &mesh, &d, &diag);
    if (r != FSP_OK) {
        tool_report(mesh_path, r, &diag);
        free_mesh(&mesh);
        return -1;
    }
    for (g = 0; g < 5; g++) {
        double p[3] = { 0, 0, 0 }, row, col;
        int n = groups[g][1] - groups[g][0] + 1;
        for (k = groups[g][0]; k <= groups[g][1]; k++) {
            if (idx[k] >= mesh.nvertices) {
                tool_error("%s: landmark vertex %d is not in %s", json_path, idx[k], mesh_path);
                free_mesh(&mesh);
                return -1;
            }
            for (j = 0; j < 3; j++)
                p[j] += mesh.positions[idx[k]][j] / n;
        }
        lmtruth_grid_of_point(scan, p, &row, &col);
        if (g < 4) {
            truth->lm.row[g] = row;
            truth->lm.col[g] = col;
        } else {
            truth->nose_row = row;
            truth->nose_col = col;
        }
    }
    free_mesh(&mesh);
    return 0;
}

void lmtruth_face_window(fsp_cylinder_desc *desc, const fsp_scan *scan, const fsp_landmarks *lm, int rows,
                         int cols)
{
    double ye = 0, ym = 0, te = 0, tm = 0, mid = 0, h, w;
    int k;
    for (k = 0; k < 2; k++) {
        ye += 0.5 * (scan->cylinder[0] + lm->row[FSP_RIGHT_EYE + k] * scan->cylinder[1]);
        ym += 0.5 * (scan->cylinder[0] + lm->row[FSP_RIGHT_MOUTH + k] * scan->cylinder[1]);
        mid += 0.25 * (lm->col[FSP_RIGHT_EYE + k] + lm->col[FSP_RIGHT_MOUTH + k]);
    }
    te = (lm->col[FSP_LEFT_EYE] - lm->col[FSP_RIGHT_EYE]) * scan->cylinder[3];
    tm = (lm->col[FSP_LEFT_MOUTH] - lm->col[FSP_RIGHT_MOUTH]) * scan->cylinder[3];
    h = (ye - ym) / 0.30;
    w = 0.5 * (te + tm) * 13.0 / 3.0;
    memset(desc, 0, sizeof *desc);
    desc->rows = rows;
    desc->cols = cols;
    desc->range_given = 1;
    desc->y_top = ye + 0.40 * h;
    desc->y_bottom = desc->y_top - h;
    desc->theta0 = scan->cylinder[2] + mid * scan->cylinder[3] - 0.5 * w;
    desc->theta1 = desc->theta0 + w;
}

int lmtruth_fran(fsp_scan *scan, lmtruth *truth, const char *dir)
{
    char vtk[4096], png[4096], fsl[4096];
    fsp_mesh mesh;
    fsp_cylinder_desc d;
    fsp_diag diag = { 0, 0, "", "" };
    fsp_result r;
    tool_image tex;
    fsp_real (*st)[2];
    int i;
    snprintf(vtk, sizeof vtk, "%s/fran_cut.vtk", dir);
    snprintf(png, sizeof png, "%s/fran_cut.png", dir);
    snprintf(fsl, sizeof fsl, "%s/fran.fsl", dir);
    if (tool_load_landmarks(&truth->lm, fsl) != 0 || load_mesh(&mesh, vtk, 1, 1) != 0)
        return -1;
    truth->nose_row = truth->nose_col = -1;
    if (tool_image_read_png(&tex, png) != 0) {
        free_mesh(&mesh);
        return -1;
    }
    memset(&d, 0, sizeof d);
    d.rows = 49;
    d.cols = 45;
    st = malloc(sizeof *st * 49 * 45);
    r = st ? fsp_scan_from_mesh(scan, st, &mesh, &d, &diag) : FSP_E_BUFFER;
    if (r == FSP_OK) {
        for (i = 0; i < scan->rows * scan->cols; i++)
            if (scan->valid[i])
                tool_image_sample(&tex, st[i][0], st[i][1], scan->rgb[i]);
        scan->has_color = 1;
    } else {
        tool_report(vtk, r, &diag);
    }
    free(st);
    tool_image_free(&tex);
    free_mesh(&mesh);
    return r == FSP_OK ? 0 : -1;
}

int lmtruth_surface_point(const fsp_scan *s, double row, double col, double p[3])
{
    int r0 = (int)floor(row), c0 = (int)floor(col), dr, dc, k;
    double w = 0, fr = row - r0, fc = col - c0;
    p[0] = p[1] = p[2] = 0;
    for (dr = 0; dr < 2; dr++)
        for (dc = 0; dc < 2; dc++) {
            int r = r0 + dr, c = c0 + dc, i;
            double wk = (dr ? fr : 1 - fr) * (dc ? fc : 1 - fc);
            if (r < 0 || r >= s->rows || c < 0 || c >= s->cols || !s->valid[i = r * s->cols + c] || wk <= 0)
                continue;
            for (k = 0; k < 3; k++)
                p[k] += wk * s->xyz[i][k];
            w += wk;
        }
    if (!(w > 0))
        return 0;
    for (k = 0; k < 3; k++)
        p[k] /= w;
    return 1;
}

double lmtruth_surface_distance(const fsp_scan *s, double r0, double c0, double r1, double c1)
{
    double steps = 8 * (fabs(r1 - r0) > fabs(c1 - c0) ? fabs(r1 - r0) : fabs(c1 - c0)) + 1, sum = 0;
    double prev[3] = { 0, 0, 0 }, chord_from[3] = { 0, 0, 0 };
    int n = (int)ceil(steps), k, have_prev, have_from;
    have_prev = lmtruth_surface_point(s, r0, c0, prev);
    have_from = have_prev;
    if (have_from)
        memcpy(chord_from, prev, sizeof prev);
    for (k = 1; k <= n; k++) {
        double t = (double)k / n, p[3];
        if (lmtruth_surface_point(s, r0 + t * (r1 - r0), c0 + t * (c1 - c0), p)) {
            if (have_prev)
                sum += sqrt((p[0] - prev[0]) * (p[0] - prev[0]) + (p[1] - prev[1]) * (p[1] - prev[1]) +
                            (p[2] - prev[2]) * (p[2] - prev[2]));
            else if (have_from)
                sum += sqrt((p[0] - chord_from[0]) * (p[0] - chord_from[0]) +
                            (p[1] - chord_from[1]) * (p[1] - chord_from[1]) +
                            (p[2] - chord_from[2]) * (p[2] - chord_from[2]));
            memcpy(prev, p, sizeof p);
            memcpy(chord_from, p, sizeof p);
            have_prev = have_from = 1;
        } else {
            have_prev = 0; /* bridge the gap by a chord from the last point on the surface */
        }
    }
    return sum;
}

double lmtruth_point_distance(const fsp_scan *s, double r0, double c0, double r1, double c1)
{
    double a[3], b[3];
    if (!lmtruth_surface_point(s, r0, c0, a) || !lmtruth_surface_point(s, r1, c1, b))
        return lmtruth_surface_distance(s, r0, c0, r1, c1);
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

double lmtruth_eye_distance(const fsp_scan *s, const fsp_landmarks *t)
{
    double a[3], b[3];
    if (!lmtruth_surface_point(s, t->row[FSP_RIGHT_EYE], t->col[FSP_RIGHT_EYE], a) ||
        !lmtruth_surface_point(s, t->row[FSP_LEFT_EYE], t->col[FSP_LEFT_EYE], b))
        return 0;
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}
