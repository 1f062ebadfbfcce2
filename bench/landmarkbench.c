/* bench/landmarkbench.c — how well the automatic characteristic points find the truth, per
 * detector (dlib's 68-point model on rendered views where built, and the geometric one),
 * and how well a mask fits with them.
 *
 * Faces: the 20 random ICT-FaceKit identities of DATA/ict-random (all 100 identity modes
 * drawn at once; their truth is the model's own 68 landmark vertices), the six shared ICT
 * meshes of DATA/ict, and Fran (her hand-picked points on her own 49 x 45 grid, with and
 * without her colour, and through the head scanner). Each ICT head goes through the head
 * scanner as `facerender fit MESH` takes it: the face window of `import --region auto`
 * (200 x 200), cut around the points the same detector found on the coarse grid.
 * Errors: the distance between the found and the true point on the scanned surface over
 * the true eye distance. Then, for the default detector (the geometric one with
 * --detector geometric): the same head in other units (x1e-6 .. x1e6), turned and pitched
 * (the meshes rotated here); and the fits pinned to the points. With --overlays DIR, the views dlib saw with its 68 points are written as
 * PNG files there. Faces whose data are absent are skipped, saying so. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "detect.h"
#include "files.h"
#include "import.h"
#include "lmtruth.h"
#include "tool.h"

#define MAXROWS 64

static const char *const ict_faces[] = { "generic_neutral_mesh", "identity000", "identity001",
                                         "identity002", "identity003", "identity004" };

typedef struct row {
    char name[64], set[16];
    int ok;
    double err[5], mean, worst, ms, score;
    double e68[68];
    int has68;
    char why[300];
} row;

typedef struct stats {
    double sum, worst;
    int n, beyond;
    double sum68[68], worst68[68];
    int n68;
} stats;

static int file_exists(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (f)
        fclose(f);
    return f != NULL;
}

static void stats_add(stats *st, const row *r)
{
    int f;
    for (f = 0; f < 4; f++) {
        st->sum += r->err[f];
        st->n++;
        st->beyond += r->err[f] > 0.10;
        if (r->err[f] > st->worst)
            st->worst = r->err[f];
    }
    if (r->has68) {
        for (f = 0; f < 68; f++) {
            st->sum68[f] += r->e68[f];
            if (r->e68[f] > st->worst68[f])
                st->worst68[f] = r->e68[f];
        }
        st->n68++;
    }
}

/* Detects on `scan` against truth t (nose: has_nose), fills the row. */
static int measure(row *out, tool_detection *det, const fsp_scan *scan, const char *name, const char *set,
                   const lmtruth *t, int has_nose, const char *overlay)
{
    double eye = lmtruth_eye_distance(scan, &t->lm), t0;
    int f;
    memset(out, 0, sizeof *out);
    snprintf(out->name, sizeof out->name, "%s", name);
    snprintf(out->set, sizeof out->set, "%s", set);
    tool_detect_options.overlay = overlay;
    t0 = tool_now();
    if (tool_detect(det, scan, &tool_detect_options, name) != 0) {
        tool_detect_options.overlay = NULL;
        snprintf(out->why, sizeof out->why, "not found (the message above)");
        return -1;
    }
    tool_detect_options.overlay = NULL;
    out->ms = 1e3 * (tool_now() - t0);
    out->ok = 1;
    out->score = det->has68 ? det->score : -1;
    for (f = 0; f < 5; f++) {
        double rr = f < 4 ? det->found.lm.row[f] : det->found.nose_row;
        double cc = f < 4 ? det->found.lm.col[f] : det->found.nose_col;
        double tr = f < 4 ? t->lm.row[f] : t->nose_row, tc = f < 4 ? t->lm.col[f] : t->nose_col;
        out->err[f] = f < 4 || has_nose ? lmtruth_point_distance(scan, rr, cc, tr, tc) / eye : -1;
    }
    for (f = 0; f < 4; f++) {
        out->mean += 0.25 * out->err[f];
        if (out->err[f] > out->worst)
            out->worst = out->err[f];
    }
    if (det->has68 && t->has68) {
        out->has68 = 1;
        for (f = 0; f < 68; f++)
            out->e68[f] =
                lmtruth_point_distance(scan, det->p68[f][0], det->p68[f][1], t->p68[f][0], t->p68[f][1]) / eye;
    }
    return 0;
}

static void print_rows(const row *rows, int n)
{
    int i, f;
    printf("| face | right_eye | left_eye | right_mouth | left_mouth | nose_tip | mean | worst | score | ms |\n");
    printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (i = 0; i < n; i++) {
        const row *r = &rows[i];
        if (!r->ok) {
            printf("| %s | %s |\n", r->name, r->why);
            continue;
        }
        printf("| %s |", r->name);
        for (f = 0; f < 5; f++)
            if (r->err[f] >= 0)
                printf(" %.3f |", r->err[f]);
            else
                printf(" — |");
        printf(" %.3f | %.3f |", r->mean, r->worst);
        if (r->score >= 0)
            printf(" %.2f |", r->score);
        else
            printf(" — |");
        printf(" %.0f |\n", r->ms);
    }
}

static int usage(FILE *f)
{
    fprintf(f, "usage: landmarkbench [--data DIR] [--fran DIR] [--detector dlib|geometric|all] [--overlays DIR]\n"
               "                     [--no-variants] [--no-fits] [--rows R] [--cols C] [--heads N]\n"
               "                     [--no-detectors] [--no-fit-mesh] [--made-only] [--facerender FR]\n"
               "                     [--head MESH ...] [--refine none|eyes|mouth|nose|all]\n"
               "                     [--param pinned|registered]\n"
               "  DIR holds ict/ and ict-random/ (default $FSP_SHARED_DATA, else ../../shared/data);\n"
               "  --fran DIR holds fran_cut.vtk, fran_cut.png and fran.fsl (default data/fran);\n"
               "  --overlays DIR: the views dlib saw, with its 68 points, as landmarks-NAME.png there;\n"
               "  --no-variants: skip the scaled and rotated heads; --no-fits: skip the fits;\n"
               "  --rows, --cols: the face window's grid (default 200 x 200);\n"
               "  --heads N: the first N of ict-random's 20 heads (default 20);\n"
               "  --no-detectors: only the fit MESH rows; --no-fit-mesh: no fit MESH rows;\n"
               "  --made-only: of the fit MESH rows, only those of the --head meshes;\n"
               "  --facerender FR: the facerender the fit MESH rows run (default $FACERENDER, else\n"
               "    build/facerender); --head MESH (up to 64): a head made by tools/data/make_testhead.py\n"
               "    fitted too, its truth in MESH's folder as NAME.json (NAME: MESH's name to the first '.';\n"
               "    bench/make_testheads.sh makes a set);\n"
               "  --refine: dlib's points of these features moved on the surface (fsp_landmarks_refine),\n"
               "    instead of detect's default;\n"
               "  --param: the parameters the fit MESH rows ask fit for (default: fit's own default)\n");
    return f == stdout ? 0 : 2;
}

static const char *g_overlays;

static const char *overlay_name(char *buf, size_t n, const char *name, int first)
{
    if (!g_overlays || !first || tool_detect_options.detector != TOOL_DETECTOR_DLIB)
        return NULL;
    snprintf(buf, n, "%s/landmarks-%s.png", g_overlays, name);
    return buf;
}

/* The fit pinned to the points found on the face window (rms_closest / eye). */
static double fit_rms(const fsp_scan *scan, const fsp_landmarks *lm, double eye)
{
    static fsp_mask mask;
    size_t size = fsp_fit_workspace_size(scan);
    void *work = malloc(size);
    fsp_params *params = tool_params_new(scan->rows, scan->cols);
    fsp_fit_desc desc;
    fsp_fit_report rep;
    fsp_diag diag = { 0, 0, -1, "", "" };
    fsp_result r = FSP_E_BUFFER;
    memset(&desc, 0, sizeof desc);
    if (work && params && fsp_param_pinned(params, scan, lm, &diag) == FSP_OK)
        r = fsp_fit_grid(&mask, scan, params, &desc, work, size, &rep, &diag);
    free(work);
    free(params);
    return r == FSP_OK ? rep.errors.rms_closest / eye : -1;
}


/* ---- `facerender fit MESH` as a user runs it, against the true points ---- */

typedef struct fitrow {
    char name[64];
    int ok;
    double rms, feat[4], found[4], worst_feat, worst_found;
    int unmeasured; /* points found in an opening: no sample of the grid under them */
    char why[160];
} fitrow;

static const char *g_facerender = "build/facerender";
static const char *g_param; /* --param: passed to fit, or NULL for fit's default */
static int g_fits_run, g_fits_failed;

/* The number after "KEY": in text (the first one), or NAN. */
static double json_number(const char *text, const char *key)
{
    char k[80];
    const char *at;
    snprintf(k, sizeof k, "\"%s\": ", key);
    at = strstr(text, k);
    return at ? strtod(at + strlen(k), NULL) : NAN;
}

/* Runs `facerender fit MESH EXTRA -o FSM --json --quiet`: its stdout in buf (NUL-ended),
 * 0 when it exits 0. Its stderr goes to errpath. */
static int run_fit(char *buf, size_t n, const char *mesh, const char *extra, const char *fsm, const char *errpath)
{
    char cmd[16384];
    size_t len = 0, got;
    FILE *p;
    int rc;
    snprintf(cmd, sizeof cmd, "'%s' fit '%s' %s%s%s -o '%s' --json --quiet 2>'%s'", g_facerender, mesh, extra,
             g_param ? " --param " : "", g_param ? g_param : "", fsm, errpath);
    if (!(p = popen(cmd, "r")))
        return -1;
    while (len + 1 < n && (got = fread(buf + len, 1, n - 1 - len, p)) > 0)
        len += got;
    buf[len] = '\0';
    rc = pclose(p);
    return rc == 0 ? 0 : -1;
}

/* The detected point F's row and col in the fit's JSON; 0 when both were read. */
static int json_point(const char *text, const char *feature, double *prow, double *pcol)
{
    char k[80];
    const char *at;
    snprintf(k, sizeof k, "\"%s\": {\"row\": ", feature);
    if (!(at = strstr(text, k)))
        return -1;
    *prow = strtod(at + strlen(k), NULL);
    at = strstr(at, "\"col\": ");
    if (!at)
        return -1;
    *pcol = strtod(at + 7, NULL);
    return isfinite(*prow) && isfinite(*pcol) ? 0 : -1;
}

/* Fits MESH with `fit` (EXTRA: options a user would give, "" for none) and measures the
 * mask against the truth: `scan` is the grid fit MESH imports (the same options: the
 * head scanner's defaults), t its true points; in_frame, when not NULL, the true points
 * in the head frame (off the surface where they lie off it). The target of each point is
 * the surface under it where there is surface within 0.15 eye distances (the ICT eye
 * centre, the lid contour's mean, lies some 4 mm behind the cornea the scan sees), else
 * the point itself (an eye opening modelled as a hole). */
static void fit_row(fitrow *out, const char *name, const char *mesh, const char *extra, const fsp_scan *scan,
                    const lmtruth *t, double in_frame[4][3], const char *tmpdir)
{
    static fsp_mask mask;
    static char json[1 << 16];
    char fsm[4200], err[4200];
    double target[4][3], eye = 0;
    int f, k;
    memset(out, 0, sizeof *out);
    snprintf(out->name, sizeof out->name, "%s", name);
    snprintf(fsm, sizeof fsm, "%s/fit.fsm", tmpdir);
    snprintf(err, sizeof err, "%s/fit.err", tmpdir);
    g_fits_run++;
    for (f = 0; f < 4; f++) {
        fsp_real sp[3];
        int have = fsp_scan_point(scan, t->lm.row[f], t->lm.col[f], sp);
        if (in_frame && have) {
            double d = 0, iod = 0;
            for (k = 0; k < 3; k++) {
                d += (sp[k] - in_frame[f][k]) * (sp[k] - in_frame[f][k]);
                iod += (in_frame[1][k] - in_frame[0][k]) * (in_frame[1][k] - in_frame[0][k]);
            }
            have = sqrt(d) <= 0.15 * sqrt(iod);
        }
        if (!have && !in_frame) {
            snprintf(out->why, sizeof out->why, "no scanned surface under the true %s", fsp_feature_name((fsp_feature)f));
            g_fits_failed++;
            return;
        }
        for (k = 0; k < 3; k++)
            target[f][k] = have ? sp[k] : in_frame[f][k];
    }
    for (k = 0; k < 3; k++)
        eye += (target[1][k] - target[0][k]) * (target[1][k] - target[0][k]);
    eye = sqrt(eye);
    if (run_fit(json, sizeof json, mesh, extra, fsm, err) != 0) {
        size_t len;
        char *e = tool_read_file(err, &len), *nl;
        const char *msg = e ? e : "";
        if (!strncmp(msg, "facerender: ", 12))
            msg += 12;
        if (e && (nl = strchr(e, '\n')))
            *nl = '\0';
        snprintf(out->why, sizeof out->why, "fit failed: %.140s", msg);
        free(e);
        g_fits_failed++;
        return;
    }
    if (tool_load_mask(&mask, fsm) != 0) {
        snprintf(out->why, sizeof out->why, "the fitted mask is unreadable");
        g_fits_failed++;
        return;
    }
    out->rms = json_number(json, "rms_closest") / eye;
    for (f = 0; f < 4; f++) {
        int r, c;
        fsp_real pt[FSP_MASK_DIM], fp[3];
        double fr, fc, d = 0, df = 0;
        /* control point (row r, col c) peaks at its Greville values u = r - 1, w = c - 1 */
        fsp_feature_cp((fsp_feature)f, &r, &c);
        fsp_mask_eval(&mask, (fsp_real)(r - 1), (fsp_real)(c - 1), pt, NULL, NULL);
        for (k = 0; k < 3; k++)
            d += (pt[k] - target[f][k]) * (pt[k] - target[f][k]);
        out->feat[f] = sqrt(d) / eye;
        /* the points fit found: on this grid, the one the fit imported */
        if (json_point(json, fsp_feature_name((fsp_feature)f), &fr, &fc) != 0 || !fsp_scan_point(scan, fr, fc, fp)) {
            out->found[f] = NAN;
        } else {
            for (k = 0; k < 3; k++)
                df += (fp[k] - target[f][k]) * (fp[k] - target[f][k]);
            out->found[f] = sqrt(df) / eye;
        }
        out->worst_feat = fmax(out->worst_feat, out->feat[f]);
        if (isfinite(out->found[f]))
            out->worst_found = fmax(out->worst_found, out->found[f]);
        else
            out->unmeasured++;
    }
    out->ok = isfinite(out->rms);
    if (!out->ok)
        snprintf(out->why, sizeof out->why, "no rms_closest in fit's JSON");
}

static void fit_print(const fitrow *r)
{
    int f;
    if (!r->ok) {
        printf("| %s | %s | | | | | | | fails |\n", r->name, r->why);
        return;
    }
    printf("| %s | %.4f |", r->name, r->rms);
    for (f = 0; f < 4; f++)
        printf(" %.3f |", r->feat[f]);
    printf(" %.3f | %.3f", r->worst_feat, r->worst_found);
    if (r->unmeasured)
        printf(" (%d in an opening: not measured)", r->unmeasured);
    printf(" | %s |\n", r->rms <= 0.02 && r->worst_feat <= 0.10 ? "meets" : "fails");
}

typedef struct fitstats {
    int n, fail, failed_fit;
    double sum_rms, worst_rms, sum_feat, worst_feat;
} fitstats;

static void fit_add(fitstats *st, const fitrow *r)
{
    int f;
    st->n++;
    if (!r->ok) {
        st->fail++;
        st->failed_fit++;
        return;
    }
    st->sum_rms += r->rms;
    st->worst_rms = fmax(st->worst_rms, r->rms);
    for (f = 0; f < 4; f++)
        st->sum_feat += r->feat[f] / 4;
    st->worst_feat = fmax(st->worst_feat, r->worst_feat);
    st->fail += !(r->rms <= 0.02 && r->worst_feat <= 0.10);
}

static void fit_summary(const char *set, const fitstats *st)
{
    int good = st->n - st->failed_fit;
    if (!st->n)
        return;
    printf("| %s | %d | %.4f | %.4f | %.3f | %.3f | %d (%d fit failed) |\n", set, st->n,
           good ? st->sum_rms / good : NAN, st->worst_rms, good ? st->sum_feat / good : NAN, st->worst_feat, st->fail,
           st->failed_fit);
}

static const char *const fit_header =
    "| head | rms_closest | right_eye | left_eye | right_mouth | left_mouth | worst | points found, worst | targets |\n"
    "|---|---:|---:|---:|---:|---:|---:|---:|---|\n";

int main(int argc, char **argv)
{
    const char *data = getenv("FSP_SHARED_DATA"), *fran = "data/fran", *which = "all";
    const char *fr_env = getenv("FACERENDER");
    char mesh[4096], json[4096], path[4096], ov[4096];
    static row rows[2][MAXROWS];
    int nrows[2] = { 0, 0 }, i, k, d, failed = 0, variants = 1, fits = 1, heads = 20, detectors = 1, fit_mesh = 1;
    int made_only = 0;
    const char *extra_heads[64];
    int nextra = 0;
    tool_detector dets[2];
    int ndet = 0;
    long lv;
    tool_import_opts auto_o;
    tool_name = "landmarkbench";
    memset(&auto_o, 0, sizeof auto_o);
    auto_o.region = TOOL_REGION_AUTO;
    auto_o.rows = auto_o.cols = 200;
    if (!data)
        data = "../../shared/data";
    if (fr_env && *fr_env)
        g_facerender = fr_env;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help"))
            return usage(stdout);
        if (!strcmp(argv[i], "--data") && i + 1 < argc)
            data = argv[++i];
        else if (!strcmp(argv[i], "--fran") && i + 1 < argc)
            fran = argv[++i];
        else if (!strcmp(argv[i], "--detector") && i + 1 < argc)
            which = argv[++i];
        else if (!strcmp(argv[i], "--overlays") && i + 1 < argc)
            g_overlays = argv[++i];
        else if (!strcmp(argv[i], "--no-variants"))
            variants = 0;
        else if (!strcmp(argv[i], "--no-fits"))
            fits = 0;
        else if (!strcmp(argv[i], "--no-detectors"))
            detectors = 0;
        else if (!strcmp(argv[i], "--no-fit-mesh"))
            fit_mesh = 0;
        else if (!strcmp(argv[i], "--made-only"))
            made_only = 1;
        else if (!strcmp(argv[i], "--facerender") && i + 1 < argc)
            g_facerender = argv[++i];
        else if (!strcmp(argv[i], "--refine") && i + 1 < argc) {
            if (tool_refine_parse(argv[i + 1], &tool_detect_options.refine) != 0)
                return usage(stderr);
            i++;
        }
        else if (!strcmp(argv[i], "--param") && i + 1 < argc &&
                 (!strcmp(argv[i + 1], "pinned") || !strcmp(argv[i + 1], "registered")))
            g_param = argv[++i];
        else if (!strcmp(argv[i], "--head") && i + 1 < argc && nextra < 64)
            extra_heads[nextra++] = argv[++i];
        else if (!strcmp(argv[i], "--heads") && i + 1 < argc && tool_parse_int(argv[i + 1], 0, 20, &lv) == 0) {
            heads = (int)lv;
            i++;
        }
        else if ((!strcmp(argv[i], "--rows") || !strcmp(argv[i], "--cols")) && i + 1 < argc &&
                 tool_parse_int(argv[i + 1], 8, 512, &lv) == 0) {
            if (!strcmp(argv[i], "--rows"))
                auto_o.rows = (int)lv;
            else
                auto_o.cols = (int)lv;
            i++;
        }
        else
            return usage(stderr);
    }
    if (strcmp(which, "all") && strcmp(which, "dlib") && strcmp(which, "geometric"))
        return usage(stderr);
    if (strcmp(which, "geometric")) {
        if (tool_detector_have_dlib())
            dets[ndet++] = TOOL_DETECTOR_DLIB;
        else
            printf("dlib: skipped, this build has no dlib\n");
    }
    if (strcmp(which, "dlib"))
        dets[ndet++] = TOOL_DETECTOR_GEOMETRIC;
    snprintf(json, sizeof json, "%s/ict/vertex_indices.json", data);
    if (!file_exists(json))
        printf("ICT: skipped, %s is absent\n", json);
    for (d = 0; d < ndet && detectors; d++) {
        stats st[3];
        static const char *const set_names[3] = { "ict-random", "ict", "fran" };
        row *R = rows[d];
        int *n = &nrows[d], s;
        memset(st, 0, sizeof st);
        tool_detect_options.detector = dets[d];
        printf("\n## detector %s\n\n", tool_detector_name(dets[d]));
        fflush(stdout);
        for (i = 0; i < heads && file_exists(json); i++) {
            lmtruth t;
            tool_detection det;
            fsp_scan *scan;
            char name[32];
            snprintf(name, sizeof name, "train%02d", i);
            snprintf(mesh, sizeof mesh, "%s/ict-random/%s.obj.gz", data, name);
            if (!file_exists(mesh)) {
                printf("%s: skipped, %s is absent\n", name, mesh);
                continue;
            }
            if (!(scan = lmtruth_ict(&t, mesh, json, &auto_o))) {
                memset(&R[*n], 0, sizeof R[*n]);
                snprintf(R[*n].name, sizeof R[*n].name, "%s", name);
                snprintf(R[*n].why, sizeof R[*n].why, "import --region auto failed (the message above)");
                snprintf(R[*n].set, sizeof R[*n].set, "ict-random");
                st[0].n += 4;
                st[0].beyond += 4;
                st[0].worst = HUGE_VAL;
                (*n)++;
                continue;
            }
            if (measure(&R[*n], &det, scan, name, "ict-random", &t, 1, overlay_name(ov, sizeof ov, name, i < 4)) == 0)
                stats_add(&st[0], &R[*n]);
            else {
                st[0].n += 4;
                st[0].beyond += 4;
                st[0].worst = HUGE_VAL;
            }
            (*n)++;
            free(scan);
        }
        for (i = 0; i < (int)(sizeof ict_faces / sizeof ict_faces[0]) && file_exists(json); i++) {
            lmtruth t;
            tool_detection det;
            fsp_scan *scan;
            snprintf(mesh, sizeof mesh, "%s/ict/%s.obj", data, ict_faces[i]);
            if (!file_exists(mesh)) {
                printf("%s: skipped, %s is absent\n", ict_faces[i], mesh);
                continue;
            }
            if (!(scan = lmtruth_ict(&t, mesh, json, &auto_o))) {
                failed = 1;
                continue;
            }
            if (measure(&R[*n], &det, scan, ict_faces[i], "ict", &t, 1, overlay_name(ov, sizeof ov, ict_faces[i], i == 0)) == 0)
                stats_add(&st[1], &R[*n]);
            else
                st[1].worst = HUGE_VAL;
            (*n)++;
            free(scan);
        }
        snprintf(path, sizeof path, "%s/fran.fsl", fran);
        snprintf(mesh, sizeof mesh, "%s/fran_cut.vtk", fran);
        if (!file_exists(path) || !file_exists(mesh)) {
            printf("fran: skipped, %s or %s is absent\n", mesh, path);
        } else {
            lmtruth t;
            tool_detection det;
            fsp_scan *scan;
            static const char *const fran_rows[3] = { "fran (her grid, colour)", "fran (her grid, no colour)",
                                                      "fran (head scanner)" };
            static const char *const fran_ov[3] = { "fran", "fran-grey", "fran-scanner" };
            for (k = 0; k < 3; k++) {
                scan = k < 2 ? lmtruth_fran(&t, fran) : lmtruth_fran_scanned(&t, fran, &auto_o);
                if (!scan) {
                    failed = 1;
                    continue;
                }
                tool_detect_options.no_color = k == 1;
                if (measure(&R[*n], &det, scan, fran_rows[k], "fran", &t, 0, overlay_name(ov, sizeof ov, fran_ov[k], 1)) == 0)
                    stats_add(&st[2], &R[*n]);
                else
                    st[2].worst = HUGE_VAL;
                tool_detect_options.no_color = 0;
                (*n)++;
                free(scan);
            }
        }
        print_rows(R, *n);
        printf("\n| set | points | mean | worst | beyond 0.10 |\n|---|---:|---:|---:|---:|\n");
        for (s = 0; s < 3; s++)
            if (st[s].n)
                printf("| %s | %d | %.3f | %.3f | %d (%.0f %%) |\n", set_names[s], st[s].n, st[s].sum / st[s].n,
                       st[s].worst, st[s].beyond, 100.0 * st[s].beyond / st[s].n);
        if (st[0].n68) {
            static const struct { const char *name; int a, b; } groups[] = {
                { "jaw 0-16", 0, 16 }, { "brows 17-26", 17, 26 }, { "nose 27-35", 27, 35 },
                { "right eye 36-41", 36, 41 }, { "left eye 42-47", 42, 47 }, { "mouth 48-67", 48, 67 } };
            printf("\nThe 68 points on ict-random (%d heads), mean and worst / eye distance by point:\n\n", st[0].n68);
            printf("| points | mean | worst | per point (mean) |\n|---|---:|---:|---|\n");
            for (s = 0; s < 6; s++) {
                double m = 0, w = 0;
                int q;
                for (q = groups[s].a; q <= groups[s].b; q++) {
                    m += st[0].sum68[q] / st[0].n68 / (groups[s].b - groups[s].a + 1);
                    if (st[0].worst68[q] > w)
                        w = st[0].worst68[q];
                }
                printf("| %s | %.3f | %.3f |", groups[s].name, m, w);
                for (q = groups[s].a; q <= groups[s].b; q++)
                    printf(" %.3f", st[0].sum68[q] / st[0].n68);
                printf(" |\n");
            }
        }
        fflush(stdout);
    }
    tool_detect_options.detector = strcmp(which, "geometric") ? TOOL_DETECTOR_AUTO : TOOL_DETECTOR_GEOMETRIC;
    if (variants && detectors && file_exists(json)) {
        /* The same heads scaled, turned and pitched: meshes written to a temporary folder. */
        static const char *const vheads[] = { "ict/generic_neutral_mesh.obj", "ict-random/train03.obj.gz",
                                              "ict-random/train11.obj.gz", "ict-random/train16.obj.gz" };
        static const double scales[] = { 1e-6, 1e-3, 1e3, 1e6 };
        static const double poses[][2] = { { 25, 10 }, { -25, -10 }, { 35, 0 }, { -35, 0 }, { 0, 15 }, { 0, -15 } };
        char dir[] = "/tmp/landmarkbench.XXXXXX", tmp[4200];
        int h;
        printf("\n## the same heads in other units and poses (detector %s)\n\n",
               tool_detector_name(tool_detect_options.detector));
        if (!mkdtemp(dir)) {
            tool_error("cannot make a temporary folder");
            return 1;
        }
        snprintf(tmp, sizeof tmp, "%s/head.obj", dir);
        printf("| head | variant | largest move of a point / eye distance, against x1 | worst error / eye distance |\n");
        printf("|---|---|---:|---:|\n");
        for (h = 0; h < (int)(sizeof vheads / sizeof vheads[0]); h++) {
            fsp_mesh m;
            lmtruth t0;
            tool_detection det0;
            fsp_scan *s0;
            snprintf(mesh, sizeof mesh, "%s/%s", data, vheads[h]);
            if (!file_exists(mesh) || tool_load_mesh(&m, mesh) != 0) {
                printf("%s: skipped, %s is absent\n", vheads[h], mesh);
                continue;
            }
            if (!(s0 = lmtruth_ict(&t0, mesh, json, &auto_o)) ||
                tool_detect(&det0, s0, &tool_detect_options, vheads[h]) != 0) {
                failed = 1;
                free(s0);
                tool_free_mesh(&m);
                continue;
            }
            for (k = 0; k < 4 + 6; k++) {
                lmtruth t;
                tool_detection det;
                row r;
                fsp_scan *s;
                double sc = k < 4 ? scales[k] : 1, yaw = k < 4 ? 0 : poses[k - 4][0], pitch = k < 4 ? 0 : poses[k - 4][1];
                char label[64];
                if (k < 4)
                    snprintf(label, sizeof label, "x%g", sc);
                else
                    snprintf(label, sizeof label, "turned %g, pitched %g", yaw, pitch);
                if (lmtruth_write_transformed(tmp, &m, sc, yaw, pitch) != 0 || !(s = lmtruth_ict(&t, tmp, json, &auto_o))) {
                    printf("| %s | %s | import failed (the message above) | |\n", vheads[h], label);
                    failed = 1;
                    continue;
                }
                if (measure(&r, &det, s, label, "variant", &t, 1,
                            k == 4 && h == 0 && g_overlays && tool_detector_have_dlib()
                                ? (snprintf(ov, sizeof ov, "%s/landmarks-turned.png", g_overlays), ov)
                                : NULL) != 0) {
                    printf("| %s | %s | not found (the message above) | |\n", vheads[h], label);
                    free(s);
                    continue;
                }
                {
                    double worst5 = 0, move = 0, eye = lmtruth_eye_distance(s, &t.lm);
                    int f;
                    for (f = 0; f < 5; f++)
                        if (r.err[f] > worst5)
                            worst5 = r.err[f];
                    if (k < 4) {
                        /* the grids of the scaled heads have the same layout as x1's */
                        for (f = 0; f < 5; f++) {
                            double a = f < 4 ? det.found.lm.row[f] : det.found.nose_row;
                            double b = f < 4 ? det.found.lm.col[f] : det.found.nose_col;
                            double a0 = f < 4 ? det0.found.lm.row[f] : det0.found.nose_row;
                            double b0 = f < 4 ? det0.found.lm.col[f] : det0.found.nose_col;
                            double mv = lmtruth_point_distance(s, a, b, a0, b0) / eye;
                            if (mv > move)
                                move = mv;
                        }
                        printf("| %s | %s | %.4f | %.3f |\n", vheads[h], label, move, worst5);
                    } else {
                        printf("| %s | %s | — | %.3f |\n", vheads[h], label, worst5);
                    }
                }
                free(s);
            }
            free(s0);
            tool_free_mesh(&m);
        }
        unlink(tmp);
        rmdir(dir);
    }
    tool_detect_options.detector = TOOL_DETECTOR_AUTO;
    if (fits && detectors && file_exists(json)) {
        printf("\n## fits pinned to the points (detector auto), rms_closest / eye distance, face window 200 x 200\n\n");
        printf("| head | rms_closest |\n|---|---:|\n");
        for (i = 0; i < 20; i += 4) {
            lmtruth t;
            tool_detection det;
            fsp_scan *scan;
            snprintf(mesh, sizeof mesh, "%s/ict-random/train%02d.obj.gz", data, i);
            if (!file_exists(mesh) || !(scan = lmtruth_ict(&t, mesh, json, &auto_o)))
                continue;
            if (tool_detect(&det, scan, &tool_detect_options, mesh) == 0)
                printf("| train%02d | %.4f |\n", i, fit_rms(scan, &det.found.lm, lmtruth_eye_distance(scan, &t.lm)));
            free(scan);
        }
    }
    if (fit_mesh) {
        /* `facerender fit MESH` run as a user runs it; the truth on the grid it imports */
        static const char *const sets[4] = { "ict-random", "ict", "fran", "made heads" };
        char dir[] = "/tmp/landmarkbench-fit.XXXXXX", extra[4200];
        fitstats fs[4];
        tool_import_opts o;
        fitrow r;
        int s;
        memset(fs, 0, sizeof fs);
        memset(&o, 0, sizeof o);
        if (!mkdtemp(dir)) {
            tool_error("cannot make a temporary folder");
            return 1;
        }
        printf("\n## fit MESH: `%s fit MESH%s%s -o head.fsm` (the default pipeline and detector)\n\n", g_facerender,
               g_param ? " --param " : "", g_param ? g_param : "");
        printf("rms_closest over the eye distance (target <= 0.02); the mask's surface at the Greville values of "
               "the four control points the points are pinned to, (row, col) = (5, 6), (5, 9), (8, 6), (8, 9) "
               "(column, row: (6, 5), (9, 5), (6, 8), (9, 8)), its distance to the true point over the eye "
               "distance (target <= 0.10); the worst of the four points fit found. True points on the grid fit "
               "imports, where the scanner's ray through each meets the surface (the point itself where no "
               "surface lies within 0.15 eye distances: an opening).\n\n%s",
               fit_header);
        fflush(stdout);
        for (i = 0; i < heads && !made_only && file_exists(json); i++) {
            lmtruth t;
            fsp_scan *scan;
            char name[32];
            snprintf(name, sizeof name, "train%02d", i);
            snprintf(mesh, sizeof mesh, "%s/ict-random/%s.obj.gz", data, name);
            if (!file_exists(mesh) || !(scan = lmtruth_ict(&t, mesh, json, &o))) {
                printf("| %s | skipped: %s is absent or does not import |\n", name, mesh);
                continue;
            }
            fit_row(&r, name, mesh, "", scan, &t, NULL, dir);
            fit_print(&r);
            fit_add(&fs[0], &r);
            fflush(stdout);
            free(scan);
        }
        for (i = 0; i < (int)(sizeof ict_faces / sizeof ict_faces[0]) && !made_only && file_exists(json); i++) {
            lmtruth t;
            fsp_scan *scan;
            snprintf(mesh, sizeof mesh, "%s/ict/%s.obj", data, ict_faces[i]);
            if (!file_exists(mesh) || !(scan = lmtruth_ict(&t, mesh, json, &o))) {
                printf("| %s | skipped: %s is absent or does not import |\n", ict_faces[i], mesh);
                continue;
            }
            fit_row(&r, ict_faces[i], mesh, "", scan, &t, NULL, dir);
            fit_print(&r);
            fit_add(&fs[1], &r);
            fflush(stdout);
            free(scan);
        }
        snprintf(mesh, sizeof mesh, "%s/fran_cut.vtk", fran);
        snprintf(path, sizeof path, "%s/fran.fsl", fran);
        if (!made_only && file_exists(mesh) && file_exists(path)) {
            lmtruth t;
            fsp_scan *scan = lmtruth_fran_scanned(&t, fran, &o);
            if (scan) {
                /* with her colour, as a user would give it */
                snprintf(extra, sizeof extra, "--texture '%s/fran_cut.png'", fran);
                fit_row(&r, "fran (colour)", mesh, extra, scan, &t, NULL, dir);
                fit_print(&r);
                fit_add(&fs[2], &r);
                free(scan);
            }
        }
        for (k = 0; k < nextra; k++) {
            /* a head made by tools/data/make_testhead.py: its truth beside it, NAME.json */
            lmtruth t;
            tool_import_info info;
            fsp_scan *scan;
            double p[5][3], inf[4][3];
            char name[64], truth[4200];
            const char *base = strrchr(extra_heads[k], '/');
            size_t n;
            base = base ? base + 1 : extra_heads[k];
            n = strcspn(base, ".");
            snprintf(name, sizeof name, "%.*s", (int)(n < 63 ? n : 63), base);
            snprintf(truth, sizeof truth, "%.*s.json", (int)(strlen(extra_heads[k]) - strlen(base) + n), extra_heads[k]);
            if (lmtruth_read_json(p, truth, name) != 0 || !(scan = tool_import(extra_heads[k], &o, &info))) {
                failed = 1;
                continue;
            }
            lmtruth_from_points(&t, inf, (const double(*)[3])p, scan, &info);
            fit_row(&r, name, extra_heads[k], "", scan, &t, inf, dir);
            fit_print(&r);
            fit_add(&fs[3], &r);
            fflush(stdout);
            free(scan);
        }
        printf("\n| set | heads | rms_closest mean | worst | Greville points mean | worst | fail a target |\n"
               "|---|---:|---:|---:|---:|---:|---:|\n");
        for (s = 0; s < 4; s++)
            fit_summary(sets[s], &fs[s]);
        snprintf(path, sizeof path, "%s/fit.fsm", dir);
        unlink(path);
        snprintf(path, sizeof path, "%s/fit_texture.png", dir);
        unlink(path);
        snprintf(path, sizeof path, "%s/fit.err", dir);
        unlink(path);
        rmdir(dir);
    }
    (void)nrows;
    return failed;
}
