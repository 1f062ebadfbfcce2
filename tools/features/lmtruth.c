/* tools/features/lmtruth.c — true characteristic points and errors along the surface. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "files.h"
#include "lmtruth.h"
#include "tool.h"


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

void lmtruth_frame_point(const fsp_head_frame *f, const fsp_real p[3], fsp_real out[3])
{
    fsp_real d[3];
    int k;
    for (k = 0; k < 3; k++)
        d[k] = p[k] - f->origin[k];
    out[0] = d[0] * f->x[0] + d[1] * f->x[1] + d[2] * f->x[2];
    out[1] = d[0] * f->y[0] + d[1] * f->y[1] + d[2] * f->y[2];
    out[2] = d[0] * f->z[0] + d[1] * f->z[1] + d[2] * f->z[2];
}

void lmtruth_grid_of(const tool_import_info *info, int rows, int cols, const fsp_real p[3], double *row, double *col)
{
    fsp_real q[3];
    /* where the scanner's ray through the point lies: its height and angle */
    lmtruth_frame_point(&info->frame, p, q);
    fsp_scan_window_to_grid(&info->window, rows, cols, q[1], atan2(q[0], q[2]), row, col);
}

int lmtruth_read_json(double p[5][3], const char *json, const char *name)
{
    static const char *const keys[5] = { "\"right_eye\"", "\"left_eye\"", "\"right_mouth\"", "\"left_mouth\"",
                                         "\"nose_tip\"" };
    size_t len;
    char *text = tool_read_file(json, &len), key[80], *at, *end;
    int f;
    if (!text)
        return -1;
    snprintf(key, sizeof key, "\"%s\"", name);
    if (!(at = strstr(text, key))) {
        tool_error("%s: no head '%s'", json, name);
        free(text);
        return -1;
    }
    /* the head's object ends where the next head's name begins (or the text ends) */
    end = strstr(at + strlen(key), "\"iod\"");
    for (f = 0; f < 5; f++) {
        char *q = strstr(at, keys[f]), *b = q ? strchr(q, '[') : NULL;
        if (!b || (end && q > end) || sscanf(b + 1, "%lf , %lf , %lf", &p[f][0], &p[f][1], &p[f][2]) != 3 ||
            !isfinite(p[f][0]) || !isfinite(p[f][1]) || !isfinite(p[f][2])) {
            tool_error("%s: head '%s': %s is missing or not three numbers", json, name, keys[f]);
            free(text);
            return -1;
        }
    }
    free(text);
    return 0;
}

void lmtruth_from_points(lmtruth *t, double in_frame[4][3], const double p[5][3], const fsp_scan *scan,
                         const tool_import_info *info)
{
    int f;
    memset(t, 0, sizeof *t);
    for (f = 0; f < 5; f++) {
        fsp_real q[3] = { p[f][0], p[f][1], p[f][2] };
        double row, col;
        lmtruth_grid_of(info, scan->rows, scan->cols, q, &row, &col);
        if (f < 4) {
            t->lm.row[f] = row;
            t->lm.col[f] = col;
            if (in_frame) {
                fsp_real e[3];
                lmtruth_frame_point(&info->frame, q, e);
                in_frame[f][0] = e[0];
                in_frame[f][1] = e[1];
                in_frame[f][2] = e[2];
            }
        } else {
            t->nose_row = row;
            t->nose_col = col;
        }
    }
}

int lmtruth_surface_points(double out[4][3], const fsp_scan *scan, const lmtruth *t)
{
    int f, n = 0;
    for (f = 0; f < 4; f++) {
        fsp_real q[3];
        if (fsp_scan_point(scan, t->lm.row[f], t->lm.col[f], q)) {
            out[f][0] = q[0];
            out[f][1] = q[1];
            out[f][2] = q[2];
            n++;
        }
    }
    return n;
}

fsp_scan *lmtruth_ict(lmtruth *truth, const char *mesh_path, const char *json_path, const tool_import_opts *o)
{
    static const int groups[5][2] = { { 36, 41 }, { 42, 47 }, { 48, 48 }, { 54, 54 }, { 30, 30 } };
    tool_import_info info;
    tool_import_opts oo = *o;
    fsp_mesh mesh;
    fsp_scan *scan;
    int idx[68], g, k, j;
    oo.no_material = 1; /* geometry only: the ICT meshes name an MTL that is not shipped */
    if (read_indices(idx, json_path) != 0 || tool_load_mesh(&mesh, mesh_path) != 0)
        return NULL;
    if (!(scan = tool_import(mesh_path, &oo, &info))) {
        tool_free_mesh(&mesh);
        return NULL;
    }
    for (g = 0; g < 5; g++) {
        double p[3] = { 0, 0, 0 }, row, col;
        int n = groups[g][1] - groups[g][0] + 1;
        for (k = groups[g][0]; k <= groups[g][1]; k++) {
            if (idx[k] >= mesh.nvertices) {
                tool_error("%s: landmark vertex %d is not in %s", json_path, idx[k], mesh_path);
                tool_free_mesh(&mesh);
                free(scan);
                return NULL;
            }
            for (j = 0; j < 3; j++)
                p[j] += mesh.positions[idx[k]][j] / n;
        }
        lmtruth_grid_of(&info, scan->rows, scan->cols, p, &row, &col);
        if (g < 4) {
            truth->lm.row[g] = row;
            truth->lm.col[g] = col;
        } else {
            truth->nose_row = row;
            truth->nose_col = col;
        }
    }
    for (k = 0; k < 68; k++)
        lmtruth_grid_of(&info, scan->rows, scan->cols, mesh.positions[idx[k]], &truth->p68[k][0], &truth->p68[k][1]);
    truth->has68 = 1;
    tool_free_mesh(&mesh);
    return scan;
}

fsp_scan *lmtruth_fran(lmtruth *truth, const char *dir)
{
    char vtk[4096], png[4096], fsl[4096];
    tool_import_opts o;
    snprintf(vtk, sizeof vtk, "%s/fran_cut.vtk", dir);
    snprintf(png, sizeof png, "%s/fran_cut.png", dir);
    snprintf(fsl, sizeof fsl, "%s/fran.fsl", dir);
    if (tool_load_landmarks(&truth->lm, fsl) != 0)
        return NULL;
    truth->nose_row = truth->nose_col = -1;
    truth->has68 = 0;
    memset(&o, 0, sizeof o);
    o.rows = 49;
    o.cols = 45;
    o.legacy = 1; /* --axis 0 0: her scanner's axis */
    o.texture = png;
    return tool_import(vtk, &o, NULL);
}

fsp_scan *lmtruth_fran_scanned(lmtruth *t, const char *dir, const tool_import_opts *o)
{
    char vtk[4096], png[4096];
    tool_import_opts oo = *o;
    tool_import_info info;
    fsp_scan *own = lmtruth_fran(t, dir), *s;
    double p[FSP_FEATURE_COUNT][3];
    int f, k, i;
    if (!own)
        return NULL;
    for (f = 0; f < FSP_FEATURE_COUNT; f++)
        if (!fsp_scan_point(own, t->lm.row[f], t->lm.col[f], p[f])) {
            tool_error("fran: no scanned surface at her %s", fsp_feature_name((fsp_feature)f));
            free(own);
            return NULL;
        }
    free(own);
    snprintf(vtk, sizeof vtk, "%s/fran_cut.vtk", dir);
    snprintf(png, sizeof png, "%s/fran_cut.png", dir);
    oo.texture = png;
    if (!(s = tool_import(vtk, &oo, &info)))
        return NULL;
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        const fsp_real *axis[3] = { info.frame.x, info.frame.y, info.frame.z };
        double q[3], e[3], best = HUGE_VAL;
        for (k = 0; k < 3; k++)
            e[k] = p[f][k] - info.frame.origin[k];
        for (k = 0; k < 3; k++)
            q[k] = e[0] * axis[k][0] + e[1] * axis[k][1] + e[2] * axis[k][2];
        for (i = 0; i < s->rows * s->cols; i++)
            if (s->valid[i]) {
                double d2 = 0;
                for (k = 0; k < 3; k++)
                    d2 += (s->xyz[i][k] - q[k]) * (s->xyz[i][k] - q[k]);
                if (d2 < best) {
                    best = d2;
                    t->lm.row[f] = i / s->cols;
                    t->lm.col[f] = i % s->cols;
                }
            }
    }
    return s;
}

double lmtruth_surface_distance(const fsp_scan *s, double r0, double c0, double r1, double c1)
{
    double steps = 8 * (fabs(r1 - r0) > fabs(c1 - c0) ? fabs(r1 - r0) : fabs(c1 - c0)) + 1, sum = 0;
    double prev[3] = { 0, 0, 0 }, chord_from[3] = { 0, 0, 0 };
    int n = (int)ceil(steps), k, have_prev, have_from;
    have_prev = fsp_scan_point(s, r0, c0, prev);
    have_from = have_prev;
    if (have_from)
        memcpy(chord_from, prev, sizeof prev);
    for (k = 1; k <= n; k++) {
        double t = (double)k / n, p[3];
        if (fsp_scan_point(s, r0 + t * (r1 - r0), c0 + t * (c1 - c0), p)) {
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
    if (!fsp_scan_point(s, r0, c0, a) || !fsp_scan_point(s, r1, c1, b))
        return lmtruth_surface_distance(s, r0, c0, r1, c1);
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

double lmtruth_eye_distance(const fsp_scan *s, const fsp_landmarks *t)
{
    double a[3], b[3];
    if (!fsp_scan_point(s, t->row[FSP_RIGHT_EYE], t->col[FSP_RIGHT_EYE], a) ||
        !fsp_scan_point(s, t->row[FSP_LEFT_EYE], t->col[FSP_LEFT_EYE], b))
        return 0;
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

/* Writes `m` with its positions p -> s R (p - c) + c as an OBJ file (triangles, no
 * texture): R turns by yaw about y (towards +x) and then pitch about x (the face up). */
int lmtruth_write_transformed(const char *path, const fsp_mesh *m, double s, double yaw, double pitch)
{
    FILE *f = fopen(path, "w");
    double c[3] = { 0, 0, 0 }, a = yaw * 3.14159265358979323846 / 180, b = pitch * 3.14159265358979323846 / 180;
    int i, k;
    if (!f) {
        tool_error("%s: cannot write", path);
        return -1;
    }
    for (i = 0; i < m->nvertices; i++)
        for (k = 0; k < 3; k++)
            c[k] += m->positions[i][k] / m->nvertices;
    for (i = 0; i < m->nvertices; i++) {
        double p[3], q[3];
        for (k = 0; k < 3; k++)
            p[k] = m->positions[i][k] - c[k];
        q[0] = cos(a) * p[0] + sin(a) * p[2];
        q[1] = p[1];
        q[2] = -sin(a) * p[0] + cos(a) * p[2];
        p[0] = q[0];
        p[1] = cos(b) * q[1] - sin(b) * q[2];
        p[2] = sin(b) * q[1] + cos(b) * q[2];
        fprintf(f, "v %.17g %.17g %.17g\n", s * (p[0] + c[0]), s * (p[1] + c[1]), s * (p[2] + c[2]));
    }
    for (i = 0; i < m->ntriangles; i++)
        fprintf(f, "f %u %u %u\n", m->triangles[i][0] + 1, m->triangles[i][1] + 1, m->triangles[i][2] + 1);
    return fclose(f) == 0 ? 0 : -1;
}

