/* bench/landmarkbench.c — how well the automatic characteristic points find the truth, and
 * how well a mask fits with them.
 *
 * Per face (the six shared ICT-FaceKit meshes through the head scanner, and Fran with her
 * hand-picked points on her native 49 x 45 grid and through the head scanner):
 *  1. the distance between each detected point and the true one on the scanned surface, as
 *     a fraction of the true eye distance, on the whole turn (import --region whole,
 *     200 x 200 or --rows x --cols) and on the face window (import --region auto, cut
 *     around the points found on the scanner's coarse grid), and on Fran's own grid (her
 *     truth is picked on that grid; on the scanner's grids it is the sample nearest in
 *     3-D to the point picked there, within half a sample);
 *  2. the fit's rms_closest over the eye distance on the face window (Fran: her grid) with
 *     equidistant parameters, pinned to the detected points, and pinned with three rounds
 *     of parameter correction.
 * Faces whose data are absent are skipped, saying so. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "files.h"
#include "import.h"
#include "lmtruth.h"
#include "tool.h"

static fsp_scan *scan;

static const char *const ict_faces[] = { "generic_neutral_mesh", "identity000", "identity001",
                                         "identity002", "identity003", "identity004" };

typedef struct stats {
    double sum, worst;
    int n;
} stats;

typedef struct row {
    char name[64];
    int ok, rows, cols;
    double spacing[2], err[5], mean, worst, ms;
    char why[400];
} row;

typedef struct fitrow {
    char name[64];
    double eye_mm, rms[3]; /* rms_closest / eye distance; < 0: the fit failed */
    char why[3][120];
} fitrow;

static int file_exists(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (f)
        fclose(f);
    return f != NULL;
}

/* Detects on `scan`, fills `found` and the row of errors / eye distance; adds to st. */
static int measure(row *out, fsp_landmarks_found *found, const char *name, const lmtruth *t, int has_nose,
                   stats *st)
{
    fsp_diag diag = { 0, 0, -1, "", "" };
    size_t size = fsp_landmarks_detect_work_size(scan->rows, scan->cols);
    void *work = malloc(size);
    double eye = lmtruth_eye_distance(scan, &t->lm), t0;
    fsp_result r;
    int f;
    memset(out, 0, sizeof *out);
    snprintf(out->name, sizeof out->name, "%s", name);
    out->rows = scan->rows;
    out->cols = scan->cols;
    if (!work) {
        tool_error("out of memory");
        return -1;
    }
    t0 = tool_now();
    r = fsp_landmarks_detect(found, scan, NULL, work, size, &diag);
    out->ms = 1e3 * (tool_now() - t0);
    free(work);
    if (r != FSP_OK) {
        snprintf(out->why, sizeof out->why, "detection failed: %s (%s: %s)", fsp_result_string(r), diag.field,
                 diag.message);
        return -1;
    }
    out->ok = 1;
    out->spacing[0] = found->spacing[0];
    out->spacing[1] = found->spacing[1];
    for (f = 0; f < 5; f++) {
        double rr = f < 4 ? found->lm.row[f] : found->nose_row, cc = f < 4 ? found->lm.col[f] : found->nose_col;
        double tr = f < 4 ? t->lm.row[f] : t->nose_row, tc = f < 4 ? t->lm.col[f] : t->nose_col;
        out->err[f] = f < 4 || has_nose ? lmtruth_point_distance(scan, rr, cc, tr, tc) / eye : -1;
    }
    for (f = 0; f < 4; f++) {
        out->mean += 0.25 * out->err[f];
        if (out->err[f] > out->worst)
            out->worst = out->err[f];
        st->sum += out->err[f];
        st->n++;
        if (out->err[f] > st->worst)
            st->worst = out->err[f];
    }
    return 0;
}

static void print_rows(const row *rows, int n)
{
    int i, f;
    printf("| face | grid | spacing | right_eye | left_eye | right_mouth | left_mouth | nose_tip | mean | worst | ms |\n");
    printf("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (i = 0; i < n; i++) {
        const row *r = &rows[i];
        if (!r->ok) {
            printf("| %s | %dx%d | %s |\n", r->name, r->rows, r->cols, r->why);
            continue;
        }
        printf("| %s | %dx%d | %.3g x %.3g |", r->name, r->rows, r->cols, r->spacing[0], r->spacing[1]);
        for (f = 0; f < 5; f++)
            if (r->err[f] >= 0)
                printf(" %.3f |", r->err[f]);
            else
                printf(" — |");
        printf(" %.3f | %.3f | %.0f |\n", r->mean, r->worst, r->ms);
    }
}

/* The three fits of `scan` with the detected points `lm`; rms_closest / eye. */
static void fits(fitrow *out, const char *name, const fsp_landmarks *lm, double eye)
{
    static fsp_mask mask;
    size_t size = fsp_fit_workspace_size(scan);
    void *work = malloc(size);
    fsp_params *params = tool_params_new(scan->rows, scan->cols);
    int k;
    memset(out, 0, sizeof *out);
    snprintf(out->name, sizeof out->name, "%s", name);
    out->eye_mm = eye;
    for (k = 0; k < 3; k++) {
        fsp_fit_desc desc;
        fsp_fit_report rep;
        fsp_diag diag = { 0, 0, -1, "", "" };
        fsp_result r;
        memset(&desc, 0, sizeof desc);
        desc.corrections = k == 2 ? 3 : 0;
        r = !params ? FSP_E_BUFFER : k == 0 ? fsp_param_equidistant(params, scan) : fsp_param_pinned(params, scan, lm, &diag);
        if (r == FSP_OK)
            r = work ? fsp_fit_grid(&mask, scan, params, &desc, work, size, &rep, &diag) : FSP_E_BUFFER;
        if (r != FSP_OK) {
            out->rms[k] = -1;
            snprintf(out->why[k], sizeof out->why[k], "fails: %s (%s)", fsp_result_name(r), diag.field);
        } else {
            out->rms[k] = rep.errors.rms_closest / eye;
        }
    }
    free(work);
    free(params);
}

/* The held-out random ICT-FaceKit identities (DIR/ict-random/trainNN.obj.gz, the
 * generic mesh's topology, so DIR/ict/vertex_indices.json maps their landmarks): the
 * geometric detector on the whole turn and on the auto face window, per point, the mean,
 * the worst and the share of points beyond 0.10 eye distances. A head whose import or
 * detection fails counts as failed (its points are not in the means). Returns the number
 * of heads that failed. */
static int ict_random(const char *data, const tool_import_opts *whole_o, const tool_import_opts *auto_o)
{
    static row rows_[2][20];
    const tool_import_opts *opts[2] = { whole_o, auto_o };
    static const char *const what[2] = { "whole turn (`--region whole`)", "face window (`--region auto`)" };
    char mesh[4096], json[4096];
    int g, i, f, n[2] = { 0, 0 }, failed[2] = { 0, 0 }, beyond[2] = { 0, 0 }, count[2] = { 0, 0 };
    double per[2][5], per_n[2][5];
    stats st[2] = { { 0, 0, 0 }, { 0, 0, 0 } };
    memset(per, 0, sizeof per);
    memset(per_n, 0, sizeof per_n);
    snprintf(json, sizeof json, "%s/ict/vertex_indices.json", data);
    snprintf(mesh, sizeof mesh, "%s/ict-random/train00.obj.gz", data);
    if (!file_exists(mesh) || !file_exists(json)) {
        printf("ict-random: skipped, %s or %s is absent\n", mesh, json);
        return 0;
    }
    for (i = 0; i < 20; i++) {
        char name[32];
        snprintf(name, sizeof name, "train%02d", i);
        snprintf(mesh, sizeof mesh, "%s/ict-random/%s.obj.gz", data, name);
        for (g = 0; g < 2; g++) {
            lmtruth t;
            fsp_landmarks_found found;
            row *r = &rows_[g][n[g]++];
            if (!(scan = lmtruth_ict(&t, mesh, json, opts[g]))) {
                memset(r, 0, sizeof *r);
                snprintf(r->name, sizeof r->name, "%s", name);
                snprintf(r->why, sizeof r->why, "import failed");
                failed[g]++;
                continue;
            }
            {
                stats one = { 0, 0, 0 };
                int rc = measure(r, &found, name, &t, 1, &one);
                if (rc == 0 && !isfinite(r->mean)) {
                    /* A true point on no scanned sample: the window missed the face. */
                    r->ok = 0;
                    snprintf(r->why, sizeof r->why, "the face window missed the face (a true point outside it)");
                    rc = -1;
                }
                if (rc == 0) {
                    st[g].sum += one.sum;
                    st[g].n += one.n;
                    if (one.worst > st[g].worst)
                        st[g].worst = one.worst;
                }
                if (rc != 0) {
                    failed[g]++;
                    free(scan);
                    continue;
                }
            }
            {
                for (f = 0; f < 5; f++) {
                    per[g][f] += r->err[f];
                    per_n[g][f]++;
                    beyond[g] += f < 4 && r->err[f] > 0.10;
                }
                count[g] += 4;
            }
            free(scan);
        }
    }
    for (g = 0; g < 2; g++) {
        printf("\nHeld-out random ICT identities (ict-random), geometric detector, %s:\n", what[g]);
        print_rows(rows_[g], n[g]);
        printf("ict-random %s: %d of %d heads failed; mean %.3f, worst %.3f, %d of %d points beyond 0.10; per point "
               "mean:", g ? "window" : "whole", failed[g], n[g], st[g].n ? st[g].sum / st[g].n : 0, st[g].worst,
               beyond[g], count[g]);
        for (f = 0; f < 5; f++)
            printf(" %s %.3f", f < 4 ? fsp_feature_name((fsp_feature)f) : "nose_tip",
                   per_n[g][f] ? per[g][f] / per_n[g][f] : 0);
        printf(" (targets: none fails, mean 0.06, worst 0.20)\n");
    }
    return failed[0] + failed[1];
}

static int usage(FILE *f)
{
    fprintf(f, "usage: landmarkbench [--data DIR] [--fran DIR] [--rows R] [--cols C] [--only ict-random]\n"
               "  DIR holds ict/ (default $FSP_SHARED_DATA, else ../../shared/data);\n"
               "  --fran DIR holds fran_cut.vtk, fran_cut.png and fran.fsl (default data/fran);\n"
               "  --rows, --cols: the scanner's grids, whole turn and face window (default 200 x 200)\n"
               "  --only ict-random: only the held-out random identities (DIR/ict-random)\n");
    return f == stdout ? 0 : 2;
}

int main(int argc, char **argv)
{
    const char *data = getenv("FSP_SHARED_DATA"), *fran = "data/fran";
    char mesh[4096], json[4096], path[4096];
    row whole[10], window[10];
    fitrow fit[8];
    int nwhole = 0, nwin = 0, nfit = 0, i, k, failed = 0, only_random = 0;
    long n;
    stats ict = { 0, 0, 0 }, ictw = { 0, 0, 0 }, fr = { 0, 0, 0 }, frw = { 0, 0, 0 }, fra = { 0, 0, 0 };
    tool_import_opts whole_o, auto_o;
    tool_name = "landmarkbench";
    memset(&whole_o, 0, sizeof whole_o);
    whole_o.region = TOOL_REGION_WHOLE;
    whole_o.rows = whole_o.cols = 200;
    memset(&auto_o, 0, sizeof auto_o);
    auto_o.region = TOOL_REGION_AUTO;
    auto_o.rows = auto_o.cols = 200;
    if (!data)
        data = "../../shared/data";
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help"))
            return usage(stdout);
        if (!strcmp(argv[i], "--only") && i + 1 < argc && !strcmp(argv[i + 1], "ict-random"))
            only_random = 1, i++;
        else if (!strcmp(argv[i], "--data") && i + 1 < argc)
            data = argv[++i];
        else if (!strcmp(argv[i], "--fran") && i + 1 < argc)
            fran = argv[++i];
        else if ((!strcmp(argv[i], "--rows") || !strcmp(argv[i], "--cols")) && i + 1 < argc &&
                 tool_parse_int(argv[i + 1], 8, 512, &n) == 0) {
            if (!strcmp(argv[i], "--rows"))
                whole_o.rows = auto_o.rows = (int)n;
            else
                whole_o.cols = auto_o.cols = (int)n;
            i++;
        } else
            return usage(stderr);
    }
    if (only_random)
        return ict_random(data, &whole_o, &auto_o) != 0;
    snprintf(json, sizeof json, "%s/ict/vertex_indices.json", data);
    for (i = 0; i < (int)(sizeof ict_faces / sizeof ict_faces[0]); i++) {
        lmtruth t;
        fsp_landmarks_found found;
        snprintf(mesh, sizeof mesh, "%s/ict/%s.obj", data, ict_faces[i]);
        if (!file_exists(mesh) || !file_exists(json)) {
            printf("%s: skipped, %s or %s is absent\n", ict_faces[i], mesh, json);
            continue;
        }
        if (!(scan = lmtruth_ict(&t, mesh, json, &whole_o)) ||
            measure(&whole[nwhole++], &found, ict_faces[i], &t, 1, &ict) != 0)
            failed = 1;
        free(scan);
        if (!(scan = lmtruth_ict(&t, mesh, json, &auto_o))) {
            failed = 1;
            continue;
        }
        if (measure(&window[nwin++], &found, ict_faces[i], &t, 1, &ictw) != 0)
            failed = 1;
        else
            fits(&fit[nfit++], ict_faces[i], &found.lm, lmtruth_eye_distance(scan, &t.lm));
        free(scan);
    }
    snprintf(path, sizeof path, "%s/fran.fsl", fran);
    snprintf(mesh, sizeof mesh, "%s/fran_cut.vtk", fran);
    if (!file_exists(path) || !file_exists(mesh)) {
        printf("fran: skipped, %s or %s is absent\n", mesh, path);
    } else {
        lmtruth t;
        fsp_landmarks_found found;
        if (!(scan = lmtruth_fran(&t, fran)) || measure(&whole[nwhole++], &found, "fran", &t, 0, &fr) != 0)
            failed = 1;
        else
            fits(&fit[nfit++], "fran", &found.lm, lmtruth_eye_distance(scan, &t.lm));
        free(scan);
        if (!(scan = lmtruth_fran_scanned(&t, fran, &whole_o)) ||
            measure(&whole[nwhole++], &found, "fran (scanner)", &t, 0, &frw) != 0)
            failed = 1;
        free(scan);
        if (!(scan = lmtruth_fran_scanned(&t, fran, &auto_o)) ||
            measure(&window[nwin++], &found, "fran (scanner)", &t, 0, &fra) != 0)
            failed = 1;
        free(scan);
    }
    printf("landmarks: distance between the detected and the true point on the scanned surface / true eye distance; "
           "spacing: the grid's median steps in the scan's units (ICT centimetres, Fran metres)\n");
    printf("\nOn the whole head (`facerender import --region whole --rows %d --cols %d`, the head scanner's full turn; Fran: "
           "what exists of it), and Fran's own 49 x 45 grid with colour:\n", whole_o.rows, whole_o.cols);
    print_rows(whole, nwhole);
    if (nwin) {
        printf("\nOn the face window of `facerender import --region auto --rows %d --cols %d` (cut around the points found on "
               "its coarse grid):\n", auto_o.rows, auto_o.cols);
        print_rows(window, nwin);
    }
    if (ict.n)
        printf("\nICT heads, whole head: mean %.3f, worst %.3f; face window: mean %.3f, worst %.3f (targets 0.05, 0.10)\n",
               ict.sum / ict.n, ict.worst, ictw.n ? ictw.sum / ictw.n : 0, ictw.worst);
    if (fr.n)
        printf("Fran: her grid mean %.3f, worst %.3f; whole: mean %.3f, worst %.3f; face window: mean %.3f, worst %.3f "
               "(targets 0.10, 0.20)\n",
               fr.sum / fr.n, fr.worst, frw.n ? frw.sum / frw.n : 0, frw.worst, fra.n ? fra.sum / fra.n : 0, fra.worst);
    if (nfit) {
        printf("\nFit rms_closest / eye distance (ICT: the face window; Fran: her grid), pinned to the detected points:\n");
        printf("| face | eye distance | equidistant | pinned | pinned + 3 corrections |\n|---|---:|---:|---:|---:|\n");
        for (i = 0; i < nfit; i++) {
            printf("| %s | %.4g |", fit[i].name, fit[i].eye_mm);
            for (k = 0; k < 3; k++)
                if (fit[i].rms[k] >= 0)
                    printf(" %.4f |", fit[i].rms[k]);
                else
                    printf(" %s |", fit[i].why[k]);
            printf("\n");
        }
        printf("(eye distance in the scan's units: ICT centimetres, Fran metres)\n");
    }
    if (ict_random(data, &whole_o, &auto_o) != 0)
        failed = 1;
    return failed;
}
