/* bench/landmarkbench.c — how well the automatic characteristic points find the truth.
 *
 * Per face (the six shared ICT-FaceKit meshes scanned by the virtual scanner, and Fran with
 * her hand-picked points), the distance along the scanned surface from each detected point
 * to the true one, as a fraction of the true eye distance; faces whose data are absent are
 * skipped, saying so. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "files.h"
#include "lmtruth.h"
#include "tool.h"

static fsp_scan scan;

static const char *const ict_faces[] = { "generic_neutral_mesh", "identity000", "identity001",
                                         "identity002", "identity003", "identity004" };
static const char *const point_names[5] = { "right_eye", "left_eye", "right_mouth", "left_mouth", "nose_tip" };

typedef struct stats {
    double sum, worst;
    int n;
} stats;

static int file_exists(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (f)
        fclose(f);
    return f != NULL;
}

/* Detects on `scan`, prints one row of errors / eye distance; adds to st. */
static int measure(const char *name, const lmtruth *t, int has_nose, stats *st, int verbose)
{
    fsp_landmarks_found found;
    fsp_diag diag = { 0, 0, "", "" };
    size_t size = fsp_landmarks_detect_work_size(scan.rows, scan.cols);
    void *work = malloc(size);
    double eye = lmtruth_eye_distance(&scan, &t->lm), err[5], t0, ms;
    fsp_result r;
    int f;
    if (!work) {
        tool_error("out of memory");
        return -1;
    }
    t0 = tool_now();
    r = fsp_landmarks_detect(&found, &scan, NULL, work, size, &diag);
    ms = 1e3 * (tool_now() - t0);
    free(work);
    if (r != FSP_OK) {
        printf("%-22s detection failed: %s (%s: %s)\n", name, fsp_result_string(r), diag.field, diag.message);
        return -1;
    }
    for (f = 0; f < 5; f++) {
        double rr = f < 4 ? found.lm.row[f] : found.nose_row, cc = f < 4 ? found.lm.col[f] : found.nose_col;
        double tr = f < 4 ? t->lm.row[f] : t->nose_row, tc = f < 4 ? t->lm.col[f] : t->nose_col;
        err[f] = lmtruth_point_distance(&scan, rr, cc, tr, tc) / eye;
        if (verbose)
            fprintf(stderr, "  %-12s found %7.2f %7.2f  true %7.2f %7.2f  conf %.2f\n", point_names[f], rr, cc, tr,
                    tc, found.confidence[f]);
    }
    printf("%-22s %3dx%-3d %5.1fx%-4.1f %6.3f %6.3f %6.3f %6.3f ", name, scan.rows, scan.cols,
           1e3 * found.spacing[0], 1e3 * found.spacing[1], err[0], err[1], err[2], err[3]);
    if (has_nose)
        printf("%6.3f", err[4]);
    else
        printf("%6s", "-");
    printf(" %6.3f %6.3f %7.1f\n", 0.25 * (err[0] + err[1] + err[2] + err[3]),
           fmax(fmax(err[0], err[1]), fmax(err[2], err[3])), ms);
    for (f = 0; f < 4; f++) {
        st->sum += err[f];
        st->n++;
        if (err[f] > st->worst)
            st->worst = err[f];
    }
    return 0;
}

static int usage(FILE *f)
{
    fprintf(f, "usage: landmarkbench [--data DIR] [--fran DIR] [--rows R] [--cols C] [--verbose]\n"
               "  DIR holds ict/ (default ../../shared/data, or $FSP_SHARED_DATA);\n"
               "  --fran DIR holds fran_cut.vtk, fran_cut.png and fran.fsl (default data/fran)\n");
    return f == stdout ? 0 : 2;
}

int main(int argc, char **argv)
{
    const char *data = getenv("FSP_SHARED_DATA"), *fran = "data/fran";
    char mesh[4096], json[4096], path[4096];
    int rows = 200, cols = 200, verbose = 0, i, failed = 0;
    long n;
    stats ict = { 0, 0, 0 }, fr = { 0, 0, 0 };
    tool_name = "landmarkbench";
    if (!data)
        data = "../../shared/data";
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help"))
            return usage(stdout);
        if (!strcmp(argv[i], "--data") && i + 1 < argc)
            data = argv[++i];
        else if (!strcmp(argv[i], "--fran") && i + 1 < argc)
            fran = argv[++i];
        else if ((!strcmp(argv[i], "--rows") || !strcmp(argv[i], "--cols")) && i + 1 < argc &&
                 tool_parse_int(argv[i + 1], 8, 512, &n) == 0) {
            if (!strcmp(argv[i], "--rows"))
                rows = (int)n;
            else
                cols = (int)n;
            i++;
        } else if (!strcmp(argv[i], "--verbose"))
            verbose = 1;
        else
            return usage(stderr);
    }
    printf("# landmarks: distance between the detected and the true point on the scanned surface / true eye distance\n");
    printf("%-22s %-7s %-10s %6s %6s %6s %6s %6s %6s %6s %7s\n", "face", "grid", "mm/sample", "r_eye", "l_eye",
           "r_mth", "l_mth", "nose", "mean", "worst", "ms");
    snprintf(json, sizeof json, "%s/ict/vertex_indices.json", data);
    for (i = 0; i < (int)(sizeof ict_faces / sizeof ict_faces[0]); i++) {
        lmtruth t;
        snprintf(mesh, sizeof mesh, "%s/ict/%s.obj", data, ict_faces[i]);
        if (!file_exists(mesh) || !file_exists(json)) {
            printf("%-22s skipped: %s or %s is absent\n", ict_faces[i], mesh, json);
            continue;
        }
        if (lmtruth_ict(&scan, &t, mesh, json, rows, cols) != 0 || measure(ict_faces[i], &t, 1, &ict, verbose) != 0)
            failed = 1;
    }
    snprintf(path, sizeof path, "%s/fran.fsl", fran);
    snprintf(mesh, sizeof mesh, "%s/fran_cut.vtk", fran);
    if (!file_exists(path) || !file_exists(mesh)) {
        printf("%-22s skipped: %s or %s is absent\n", "fran", mesh, path);
    } else {
        lmtruth t;
        if (lmtruth_fran(&scan, &t, fran) != 0 || measure("fran", &t, 0, &fr, verbose) != 0)
            failed = 1;
    }
    if (ict.n)
        printf("ICT heads: mean %.3f, worst %.3f (targets 0.05, 0.10)\n", ict.sum / ict.n, ict.worst);
    if (fr.n)
        printf("Fran: mean %.3f, worst %.3f (targets 0.10, 0.20)\n", fr.sum / fr.n, fr.worst);
    return failed;
}
