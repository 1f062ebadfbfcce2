/* bench/refinebench.c — what the refinement overlays buy: the distance from the exported
 * surface of a fitted mask (trim holes cut, as `facerender export` writes it) to the
 * scanned skin, unrefined and refined, over the mouth, the eyes and the whole mask.
 *
 * Each head is fitted as `facerender fit MESH` does it (the head scanner's face window at
 * 200 x 200, points found, registered to the built-in template (pinned where that refuses
 * the head; --param pinned: pinned), three corrections), then refined as `fit --refine
 * mouth,eyes --levels 1` and `--levels 2` do it. Each mask is exported at --resolution
 * (default 121 x 157); every exported triangle's centroid is a sample weighted by the
 * triangle's area, and its distance is to the closest point of the mesh's triangles (the
 * skin), in the head scanner's frame. The regions: samples within 0.40 eye distances of
 * the mouth corners' midpoint, within 0.25 of either eye centre, and all of them; the
 * points and the eye distance are the heads' true ones (ict-random/landmarks_truth.json;
 * Fran's fran.fsl). The features: the refined surface at the characteristic control
 * points' Greville values against the true points where the scanner's ray through them
 * meets the surface, as a fraction of the eye distance.
 *
 * usage: refinebench [--data DIR] [--fran DIR] [--heads N] [--resolution U W]
 *                    [--smooth LAMBDA] [--robust ROUNDS] [--corrections ROUNDS]
 *                    [--unfold N] (fsp_refine_desc's; 0: defaults) [--corrected]
 *                    [--param pinned|registered]
 *   --corrected refines from the parameters the base fit ends at (fsp_fit_desc.uw_out)
 *   instead of the pinned ones fit gives the refinement.
 *                    [--calibration N]
 *   --calibration N measures ict/identity000..N-1 instead (their landmark vertices from
 *   ict/vertex_indices.json): the heads the refinement's constants were chosen on.
 *   DIR holds ict-random/ (default $FSP_SHARED_DATA, else ../../shared/data); the first N
 *   (default 4) of its 20 heads are measured, then Fran (--fran DIR, default data/fran). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "export.h"
#include "files.h"
#include "import.h"
#include "lmtruth.h"
#include "template.h"
#include "tool.h"

/* ---- closest points on a triangle mesh, through a uniform grid of cells ---- */

typedef struct skin {
    int ntris;
    double (*v)[3][3];           /* the triangles' corners */
    double lo[3], cell;
    int n[3];
    int *start, *list;           /* cell c holds list[start[c] .. start[c + 1]) */
} skin;

static double tri_dist2(const double p[3], double t[3][3])
{
    /* Ericson, Real-Time Collision Detection, 5.1.5 */
    double ab[3], ac[3], ap[3], bp[3], cp[3], d1, d2, d3, d4, d5, d6, va, vb, vc, v, w, q[3], den;
    int k;
    for (k = 0; k < 3; k++) {
        ab[k] = t[1][k] - t[0][k];
        ac[k] = t[2][k] - t[0][k];
        ap[k] = p[k] - t[0][k];
    }
#define DOT(a, b) ((a)[0] * (b)[0] + (a)[1] * (b)[1] + (a)[2] * (b)[2])
    d1 = DOT(ab, ap);
    d2 = DOT(ac, ap);
    if (d1 <= 0 && d2 <= 0) {
        for (k = 0; k < 3; k++)
            q[k] = t[0][k];
        goto done;
    }
    for (k = 0; k < 3; k++)
        bp[k] = p[k] - t[1][k];
    d3 = DOT(ab, bp);
    d4 = DOT(ac, bp);
    if (d3 >= 0 && d4 <= d3) {
        for (k = 0; k < 3; k++)
            q[k] = t[1][k];
        goto done;
    }
    vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        v = d1 / (d1 - d3);
        for (k = 0; k < 3; k++)
            q[k] = t[0][k] + v * ab[k];
        goto done;
    }
    for (k = 0; k < 3; k++)
        cp[k] = p[k] - t[2][k];
    d5 = DOT(ab, cp);
    d6 = DOT(ac, cp);
    if (d6 >= 0 && d5 <= d6) {
        for (k = 0; k < 3; k++)
            q[k] = t[2][k];
        goto done;
    }
    vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        w = d2 / (d2 - d6);
        for (k = 0; k < 3; k++)
            q[k] = t[0][k] + w * ac[k];
        goto done;
    }
    va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        for (k = 0; k < 3; k++)
            q[k] = t[1][k] + w * (t[2][k] - t[1][k]);
        goto done;
    }
    den = 1.0 / (va + vb + vc);
    v = vb * den;
    w = vc * den;
    for (k = 0; k < 3; k++)
        q[k] = t[0][k] + ab[k] * v + ac[k] * w;
done:
    for (k = 0; k < 3; k++)
        q[k] -= p[k];
    return DOT(q, q);
#undef DOT
}

static int cell_of(const skin *s, int k, double x)
{
    int c = (int)floor((x - s->lo[k]) / s->cell);
    return c < 0 ? 0 : c >= s->n[k] ? s->n[k] - 1 : c;
}

/* The skin: mesh triangles in the head frame f, in cells of side `cell`. 0 on success. */
static int skin_build(skin *s, const fsp_mesh *m, const fsp_head_frame *f, double cell)
{
    double hi[3];
    int i, k, c, total = 0, pass, *fill = NULL;
    memset(s, 0, sizeof *s);
    s->ntris = m->ntriangles;
    s->v = malloc(sizeof *s->v * (size_t)m->ntriangles);
    if (!s->v)
        return -1;
    for (k = 0; k < 3; k++) {
        s->lo[k] = 1e300;
        hi[k] = -1e300;
    }
    for (i = 0; i < m->ntriangles; i++)
        for (c = 0; c < 3; c++) {
            lmtruth_frame_point(f, m->positions[m->triangles[i][c]], s->v[i][c]);
            for (k = 0; k < 3; k++) {
                s->lo[k] = fmin(s->lo[k], s->v[i][c][k]);
                hi[k] = fmax(hi[k], s->v[i][c][k]);
            }
        }
    s->cell = cell;
    for (k = 0; k < 3; k++)
        s->n[k] = (int)((hi[k] - s->lo[k]) / cell) + 1;
    s->start = calloc((size_t)s->n[0] * (size_t)s->n[1] * (size_t)s->n[2] + 1, sizeof(int));
    if (!s->start)
        return -1;
    /* two passes: count the cells each triangle's box covers, then fill */
    for (pass = 0; pass < 2; pass++) {
        for (i = 0; i < s->ntris; i++) {
            int a[3], b[3], x, y, z;
            for (k = 0; k < 3; k++) {
                double l = fmin(fmin(s->v[i][0][k], s->v[i][1][k]), s->v[i][2][k]);
                double h = fmax(fmax(s->v[i][0][k], s->v[i][1][k]), s->v[i][2][k]);
                a[k] = cell_of(s, k, l);
                b[k] = cell_of(s, k, h);
            }
            for (x = a[0]; x <= b[0]; x++)
                for (y = a[1]; y <= b[1]; y++)
                    for (z = a[2]; z <= b[2]; z++) {
                        int id = (x * s->n[1] + y) * s->n[2] + z;
                        if (pass == 0)
                            s->start[id + 1]++;
                        else
                            s->list[fill[id]++] = i;
                    }
        }
        if (pass == 0) {
            int ncell = s->n[0] * s->n[1] * s->n[2];
            for (c = 0; c < ncell; c++)
                s->start[c + 1] += s->start[c];
            total = s->start[ncell];
            s->list = malloc(sizeof(int) * (size_t)(total ? total : 1));
            fill = malloc(sizeof(int) * (size_t)ncell);
            if (!s->list || !fill)
                return -1;
            memcpy(fill, s->start, sizeof(int) * (size_t)ncell);
        }
    }
    free(fill);
    return 0;
}

static double skin_distance(const skin *s, const double p[3])
{
    int c[3], r, k;
    double best = 1e300;
    for (k = 0; k < 3; k++)
        c[k] = cell_of(s, k, p[k]);
    for (r = 0; r < 64; r++) {
        int x, y, z;
        for (x = c[0] - r; x <= c[0] + r; x++)
            for (y = c[1] - r; y <= c[1] + r; y++)
                for (z = c[2] - r; z <= c[2] + r; z++) {
                    int id, j;
                    if (x < 0 || y < 0 || z < 0 || x >= s->n[0] || y >= s->n[1] || z >= s->n[2])
                        continue;
                    if (abs(x - c[0]) != r && abs(y - c[1]) != r && abs(z - c[2]) != r)
                        continue; /* only the shell of ring r */
                    id = (x * s->n[1] + y) * s->n[2] + z;
                    for (j = s->start[id]; j < s->start[id + 1]; j++) {
                        double d = tri_dist2(p, s->v[s->list[j]]);
                        best = d < best ? d : best;
                    }
                }
        /* every point in rings beyond r is at least r cells away */
        if (best < 1e300 && sqrt(best) <= (double)r * s->cell)
            break;
    }
    return sqrt(best);
}

static void skin_free(skin *s)
{
    free(s->v);
    free(s->start);
    free(s->list);
}

static int file_exists(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (f)
        fclose(f);
    return f != NULL;
}

/* ---- one head ---- */

enum { R_MOUTH, R_EYES, R_WHOLE, REGIONS };
static const char *const region_names[REGIONS] = { "mouth", "eyes", "whole" };

typedef struct measure {
    double rms[REGIONS];
    double feature;  /* worst feature, in eye distances */
    double turn;     /* the largest turn of the normal between neighbours, degrees */
    int cps;
} measure;

static int nu_out = 121, nw_out = 157;
static double g_smooth, g_robust, g_corrections, g_unfold;
static int g_corrected;
static int g_pinned; /* --param pinned */
/* the fold guard's work at level 2 (fsp_refine_overlay_report): overlays stiffened and
 * left out, heads with any */
static int g_stiffened, g_dropped, g_guarded_heads;

/* The surface's unit normal at (u, w) from fsp_mask_eval's partials. */
static void unit_normal(const fsp_mask *mask, double u, double w, double n[3])
{
    fsp_real pt[FSP_MASK_DIM], du[FSP_MASK_DIM], dw[FSP_MASK_DIM], l;
    fsp_mask_eval(mask, u, w, pt, du, dw);
    n[0] = du[1] * dw[2] - du[2] * dw[1];
    n[1] = du[2] * dw[0] - du[0] * dw[2];
    n[2] = du[0] * dw[1] - du[1] * dw[0];
    l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (l > 0) {
        n[0] /= l;
        n[1] /= l;
        n[2] /= l;
    }
}

/* A turn above this many degrees between points 1/64 apart is counted as a fold. */
#define FOLD_TURN 45

/* Folds: the largest angle (degrees) between the normals of neighbouring points 1/64
 * apart in u or w over the level-1 rectangles of both regions, outside the trims. A
 * smooth surface turns a few degrees there; a fold, where the surface doubles back,
 * close to 180. */
static double max_turn(const fsp_mask *mask)
{
    enum { STEPS = 64 };
    static double nrm[10 * STEPS + 1][13 * STEPS + 1][3];
    static unsigned char out[10 * STEPS + 1][13 * STEPS + 1];
    const char *const names[2] = { "mouth", "eyes" };
    double worst = 0;
    int rg, i, j, k;
    for (rg = 0; rg < 2; rg++) {
        int rect[4];
        fsp_refine_region_rect(names[rg], 1, rect);
        for (i = rect[0] * STEPS; i <= rect[1] * STEPS; i++)
            for (j = rect[2] * STEPS; j <= rect[3] * STEPS; j++) {
                out[i][j] = fsp_mask_trim_at(mask, (double)i / STEPS, (double)j / STEPS) >= 0;
                if (!out[i][j])
                    unit_normal(mask, (double)i / STEPS, (double)j / STEPS, nrm[i][j]);
            }
        for (i = rect[0] * STEPS; i <= rect[1] * STEPS; i++)
            for (j = rect[2] * STEPS; j <= rect[3] * STEPS; j++) {
                const int nb[2][2] = { { i + 1, j }, { i, j + 1 } };
                if (out[i][j])
                    continue;
                for (k = 0; k < 2; k++) {
                    int a = nb[k][0], b = nb[k][1];
                    double c;
                    if (a > rect[1] * STEPS || b > rect[3] * STEPS || out[a][b])
                        continue;
                    c = nrm[i][j][0] * nrm[a][b][0] + nrm[i][j][1] * nrm[a][b][1] + nrm[i][j][2] * nrm[a][b][2];
                    worst = fmax(worst, acos(fmax(-1.0, fmin(1.0, c))) * (180 / 3.14159265358979323846));
                }
            }
    }
    return worst;
}

/* The region rms of `mask` against the skin; truth points p (head frame), eye distance. */
static int measure_mask(measure *out, const fsp_mask *mask, const skin *s, double p[4][3],
                        double eye, double surf[4][3])
{
    tool_mesh mesh;
    double sum[REGIONS] = { 0, 0, 0 }, area[REGIONS] = { 0, 0, 0 }, mouth[3];
    int i, k, f;
    if (tool_mesh_build(&mesh, mask, nu_out, nw_out) != 0)
        return -1;
    for (k = 0; k < 3; k++)
        mouth[k] = 0.5 * (p[FSP_RIGHT_MOUTH][k] + p[FSP_LEFT_MOUTH][k]);
    for (i = 0; i < mesh.ntris; i++) {
        const uint32_t *tt = mesh.indices + 3 * i;
        size_t t[3] = { tt[0], tt[1], tt[2] };
        double c[3], e1[3], e2[3], n[3], a, d, dm = 0, de0 = 0, de1 = 0;
        for (k = 0; k < 3; k++) {
            c[k] = (mesh.positions[3 * t[0] + (size_t)k] + mesh.positions[3 * t[1] + (size_t)k] + mesh.positions[3 * t[2] + (size_t)k]) / 3;
            e1[k] = mesh.positions[3 * t[1] + (size_t)k] - mesh.positions[3 * t[0] + (size_t)k];
            e2[k] = mesh.positions[3 * t[2] + (size_t)k] - mesh.positions[3 * t[0] + (size_t)k];
        }
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = e1[0] * e2[1] - e1[1] * e2[0];
        a = 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (!(a > 0))
            continue;
        for (k = 0; k < 3; k++) {
            dm += (c[k] - mouth[k]) * (c[k] - mouth[k]);
            de0 += (c[k] - p[FSP_RIGHT_EYE][k]) * (c[k] - p[FSP_RIGHT_EYE][k]);
            de1 += (c[k] - p[FSP_LEFT_EYE][k]) * (c[k] - p[FSP_LEFT_EYE][k]);
        }
        d = skin_distance(s, c);
        sum[R_WHOLE] += a * d * d;
        area[R_WHOLE] += a;
        if (sqrt(dm) <= 0.40 * eye) {
            sum[R_MOUTH] += a * d * d;
            area[R_MOUTH] += a;
        }
        if (sqrt(de0) <= 0.25 * eye || sqrt(de1) <= 0.25 * eye) {
            sum[R_EYES] += a * d * d;
            area[R_EYES] += a;
        }
    }
    for (k = 0; k < REGIONS; k++)
        out->rms[k] = area[k] > 0 ? sqrt(sum[k] / area[k]) : NAN;
    out->feature = 0;
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        int r, c;
        fsp_real pt[FSP_MASK_DIM], dd = 0;
        fsp_feature_cp((fsp_feature)f, &r, &c);
        fsp_mask_eval(mask, (fsp_real)(r - 1), (fsp_real)(c - 1), pt, NULL, NULL);
        for (k = 0; k < 3; k++)
            dd += (pt[k] - surf[f][k]) * (pt[k] - surf[f][k]);
        out->feature = fmax(out->feature, sqrt(dd) / eye);
    }
    out->cps = fsp_refine_cp_count(mask);
    out->turn = max_turn(mask);
    tool_mesh_free(&mesh);
    return 0;
}

/* Fits the scan as `fit MESH` does, and the refined copies at levels 1 and 2. */
static int fit_masks(fsp_mask masks[3], const fsp_scan *scan, const char *name)
{
    fsp_params *params = tool_params_new(scan->rows, scan->cols);
    fsp_params *fitted = tool_params_new(scan->rows, scan->cols);
    fsp_landmarks lm;
    fsp_fit_desc fd;
    fsp_refine_desc rd;
    fsp_diag d = { 0, 0, -1, "", "" };
    size_t ws, rs;
    void *work = NULL;
    fsp_result r = FSP_E_BUFFER;
    int L;
    memset(&rd, 0, sizeof rd);
    rd.regions = FSP_REFINE_MOUTH | FSP_REFINE_EYES;
    rd.levels = 2;
    rd.smooth = g_smooth;
    rd.robust = (int)g_robust;
    rd.corrections = (int)g_corrections;
    rd.unfold = (int)g_unfold;
    if (!params || !fitted)
        goto done;
    if (tool_detect_landmarks(&lm, scan, name, NULL) != 0) {
        free(params);
        free(fitted);
        return -1; /* the detector said why */
    }
    /* fit MESH's parameters: registered, pinned where the registration refuses the head */
    if ((g_pinned || tool_param_registered(params, scan, &lm, NULL, NULL, NULL, name, NULL, 0) != 0) &&
        (r = fsp_param_pinned(params, scan, &lm, &d)) != FSP_OK)
        goto done;
    ws = fsp_fit_workspace_size(scan);
    rs = fsp_refine_workspace_size(scan, &rd);
    if (!(work = malloc(ws > rs ? ws : rs)))
        goto done;
    memset(&fd, 0, sizeof fd);
    fd.corrections = 3; /* as fit does for a pinned fit */
    fd.uw_out = fitted->uw;
    fsp_mask_init(&masks[0]);
    fsp_mask_default_trims(&masks[0]);
    if ((r = fsp_fit_grid(&masks[0], scan, params, &fd, work, ws, NULL, &d)) != FSP_OK)
        goto done;
    fitted->rows = params->rows;
    fitted->cols = params->cols;
    fitted->kind = params->kind;
    fitted->separable = 0;
    for (L = 1; L <= 2; L++) {
        fsp_refine_report rep;
        int k, any = 0;
        rd.levels = L;
        masks[L] = masks[0];
        if ((r = fsp_refine_fit(&masks[L], scan, g_corrected ? fitted : params, &rd, work, rs, &rep, &d)) !=
            FSP_OK)
            goto done;
        for (k = 0; L == 2 && k < rep.noverlays; k++) {
            g_stiffened += rep.overlay[k].stiffened > 0;
            g_dropped += rep.overlay[k].dropped;
            any |= rep.overlay[k].stiffened > 0;
        }
        g_guarded_heads += any;
    }
done:
    if (r != FSP_OK)
        tool_report(name, r, &d);
    free(work);
    free(params);
    free(fitted);
    return r == FSP_OK ? 0 : -1;
}

typedef struct headrow {
    char name[32];
    measure m[3];
} headrow;

static int measure_head(headrow *row, const char *name, const char *mesh_path, double truth_mesh[5][3],
                        const char *fran_dir, const char *ict_json)
{
    static fsp_mask masks[3];
    tool_import_opts o;
    tool_import_info info;
    fsp_mesh mesh;
    fsp_scan *scan;
    skin s;
    double p[4][3], surf[4][3], eye = 0;
    int k, L, rc = -1;
    memset(&o, 0, sizeof o);
    if (tool_load_mesh(&mesh, mesh_path) != 0)
        return -1;
    if (!(scan = tool_import(mesh_path, &o, &info))) {
        tool_free_mesh(&mesh);
        return -1;
    }
    {
        /* Fran's hand-picked points moved onto this grid; an ICT head's landmark vertices
         * (vertex_indices.json) or its five points (landmarks_truth.json) where the
         * scanner's rays through them meet the surface */
        lmtruth t;
        fsp_scan *s2 = NULL;
        if (fran_dir || ict_json) {
            if (!(s2 = fran_dir ? lmtruth_fran_scanned(&t, fran_dir, &o) : lmtruth_ict(&t, mesh_path, ict_json, &o)))
                goto done;
            if (lmtruth_surface_points(p, s2, &t) != 4) {
                free(s2);
                goto done;
            }
            free(s2);
            memcpy(surf, p, sizeof p);
        } else {
            lmtruth_from_points(&t, p, (const double(*)[3])truth_mesh, scan, &info);
            memcpy(surf, p, sizeof p); /* off the surface where no sample lies under a point */
            lmtruth_surface_points(surf, scan, &t);
        }
    }
    for (k = 0; k < 3; k++)
        eye += (p[FSP_LEFT_EYE][k] - p[FSP_RIGHT_EYE][k]) * (p[FSP_LEFT_EYE][k] - p[FSP_RIGHT_EYE][k]);
    eye = sqrt(eye);
    if (fit_masks(masks, scan, name) != 0 || skin_build(&s, &mesh, &info.frame, eye / 12) != 0)
        goto done;
    snprintf(row->name, sizeof row->name, "%s", name);
    for (L = 0; L < 3; L++)
        if (measure_mask(&row->m[L], &masks[L], &s, p, eye, surf) != 0) {
            skin_free(&s);
            goto done;
        }
    skin_free(&s);
    rc = 0;
done:
    free(scan);
    tool_free_mesh(&mesh);
    return rc;
}

static int usage(FILE *f)
{
    fprintf(f, "usage: refinebench [--data DIR] [--fran DIR] [--heads N] [--resolution U W]\n"
               "                   [--smooth LAMBDA] [--robust ROUNDS] [--corrections ROUNDS]\n"
               "                   [--unfold N] (negative: the fold guard off) [--corrected]\n"
               "                   [--calibration N] (ict/identity000..N-1 instead, N 0..5)\n"
               "                   [--param pinned|registered] (default: registered, as fit MESH)\n");
    return f == stdout ? 0 : 2;
}

int main(int argc, char **argv)
{
    const char *data = getenv("FSP_SHARED_DATA"), *fran = "data/fran";
    headrow rows[24];
    int nrow = 0, heads = 4, calib = 0, failed = 0, i, L, k;
    double sum[3][REGIONS], worst_feature[3] = { 0, 0, 0 }, moved = 0, turn[3] = { 0, 0, 0 };
    int folded[3] = { 0, 0, 0 };
    int good = 0;
    long n, n2;
    tool_name = "refinebench";
    if (!data)
        data = "../../shared/data";
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help"))
            return usage(stdout);
        if (!strcmp(argv[i], "--data") && i + 1 < argc)
            data = argv[++i];
        else if (!strcmp(argv[i], "--fran") && i + 1 < argc)
            fran = argv[++i];
        else if (!strcmp(argv[i], "--heads") && i + 1 < argc && tool_parse_int(argv[i + 1], 0, 20, &n) == 0) {
            heads = (int)n;
            i++;
        } else if (!strcmp(argv[i], "--calibration") && i + 1 < argc && tool_parse_int(argv[i + 1], 0, 5, &n) == 0) {
            calib = (int)n;
            heads = 0;
            fran = "";
            i++;
        } else if (!strcmp(argv[i], "--smooth") && i + 1 < argc && tool_parse_real(argv[i + 1], &g_smooth) == 0) {
            i++;
        } else if (!strcmp(argv[i], "--robust") && i + 1 < argc && tool_parse_real(argv[i + 1], &g_robust) == 0) {
            i++;
        } else if (!strcmp(argv[i], "--corrections") && i + 1 < argc &&
                   tool_parse_real(argv[i + 1], &g_corrections) == 0) {
            i++;
        } else if (!strcmp(argv[i], "--corrected")) {
            g_corrected = 1;
        } else if (!strcmp(argv[i], "--param") && i + 1 < argc &&
                   (!strcmp(argv[i + 1], "pinned") || !strcmp(argv[i + 1], "registered"))) {
            g_pinned = !strcmp(argv[++i], "pinned");
        } else if (!strcmp(argv[i], "--unfold") && i + 1 < argc && tool_parse_real(argv[i + 1], &g_unfold) == 0) {
            i++;
        } else if (!strcmp(argv[i], "--resolution") && i + 2 < argc &&
                   tool_parse_int(argv[i + 1], 2, 1024, &n) == 0 && tool_parse_int(argv[i + 2], 2, 1024, &n2) == 0) {
            nu_out = (int)n;
            nw_out = (int)n2;
            i += 2;
        } else
            return usage(stderr);
    }
    for (i = 0; i < calib; i++) {
        /* the heads the constants were chosen on, kept apart from those measured */
        char name[32], mesh[4096], json[4096];
        snprintf(name, sizeof name, "id%03d", i);
        snprintf(mesh, sizeof mesh, "%s/ict/identity%03d.obj", data, i);
        snprintf(json, sizeof json, "%s/ict/vertex_indices.json", data);
        if (!file_exists(mesh) || !file_exists(json)) {
            printf("%s: skipped, %s or %s is absent\n", name, mesh, json);
            continue;
        }
        if (measure_head(&rows[nrow], name, mesh, NULL, NULL, json) != 0) {
            printf("%s: left out, its fit failed\n", name);
            failed++;
            continue;
        }
        nrow++;
    }
    for (i = 0; i < heads; i++) {
        char name[32], mesh[4096], json[4096];
        double truth[5][3];
        snprintf(name, sizeof name, "train%02d", i);
        snprintf(mesh, sizeof mesh, "%s/ict-random/%s.obj.gz", data, name);
        snprintf(json, sizeof json, "%s/ict-random/landmarks_truth.json", data);
        if (!file_exists(mesh) || !file_exists(json)) {
            printf("%s: skipped, %s or %s is absent\n", name, mesh, json);
            continue;
        }
        if (lmtruth_read_json(truth, json, name) != 0)
            return 1;
        /* a head whose import or fit fails (the message above says why) is left out */
        if (measure_head(&rows[nrow], name, mesh, truth, NULL, NULL) != 0) {
            printf("%s: left out, its fit failed\n", name);
            failed++;
            continue;
        }
        nrow++;
    }
    {
        char vtk[4096];
        snprintf(vtk, sizeof vtk, "%s/fran_cut.vtk", fran);
        if (!*fran)
            ;
        else if (!file_exists(vtk))
            printf("fran: skipped, %s is absent\n", vtk);
        else if (measure_head(&rows[nrow], "fran", vtk, NULL, fran, NULL) != 0)
            return 1;
        else
            nrow++;
    }
    printf("# distance from the exported surface (%d x %d, holes cut) to the skin, rms per region;\n"
           "# ratio = refined / unrefined; levels 1 and 2 of fit --refine mouth,eyes; %s parameters\n",
           nu_out, nw_out, g_pinned ? "pinned" : "registered");
    printf("%-8s %-6s %12s %12s %12s %8s %8s\n", "head", "region", "unrefined", "level1", "level2", "ratio1",
           "ratio2");
    memset(sum, 0, sizeof sum);
    for (i = 0; i < nrow; i++) {
        for (k = 0; k < REGIONS; k++) {
            const measure *m = rows[i].m;
            printf("%-8s %-6s %12.5g %12.5g %12.5g %8.3f %8.3f\n", rows[i].name, region_names[k], m[0].rms[k],
                   m[1].rms[k], m[2].rms[k], m[1].rms[k] / m[0].rms[k], m[2].rms[k] / m[0].rms[k]);
            for (L = 1; L < 3; L++)
                sum[L][k] += m[L].rms[k] / m[0].rms[k];
        }
        for (L = 0; L < 3; L++) {
            worst_feature[L] = fmax(worst_feature[L], rows[i].m[L].feature);
            moved = fmax(moved, fabs(rows[i].m[L].feature - rows[i].m[0].feature));
        }
        good += rows[i].m[2].feature <= 0.10;
        printf("%-8s %-6s %12.1f %12.1f %12.1f\n", rows[i].name, "turn", rows[i].m[0].turn, rows[i].m[1].turn,
               rows[i].m[2].turn);
        for (L = 0; L < 3; L++) {
            turn[L] = fmax(turn[L], rows[i].m[L].turn);
            folded[L] += rows[i].m[L].turn > FOLD_TURN;
        }
    }
    if (nrow) {
        printf("# mean ratio over %d heads (%d left out): ", nrow, failed);
        for (k = 0; k < REGIONS; k++)
            printf("%s %.3f / %.3f%s", region_names[k], sum[1][k] / nrow, sum[2][k] / nrow,
                   k + 1 < REGIONS ? ", " : "\n");
        printf("# targets: mouth <= 0.5, eyes <= 0.8, whole <= 1.05; overlay control points: level1 %d, "
               "level2 %d (target <= 500)\n",
               rows[0].m[1].cps, rows[0].m[2].cps);
        printf("# worst feature (Greville-value point to the true point, eye distances): unrefined %.3f, "
               "level1 %.3f, level2 %.3f (target <= 0.10); within 0.10 on %d of %d heads refined; "
               "refining moved a feature's error by %.4f at most\n",
               worst_feature[0], worst_feature[1], worst_feature[2], good, nrow, moved);
        printf("# turn: the largest angle between normals 1/64 apart over the overlays (degrees; a fold "
               "is near 180): unrefined %.1f, level1 %.1f, level2 %.1f at most; above %d on %d, %d, %d "
               "heads\n",
               turn[0], turn[1], turn[2], FOLD_TURN, folded[0], folded[1], folded[2]);
        printf("# fold guard at level 2: %d overlays stiffened on %d heads, %d left out\n", g_stiffened,
               g_guarded_heads, g_dropped);
    }
    return 0;
}
