/* tools/cmd_fit.c — facerender synth, fit, eval: the scan-to-mask part of the CLI. */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "commands.h"
#include "detect.h"
#include "files.h"
#include "fit_eyes.h"
#include "fit_mouth.h"
#include "fit_refine.h"
#include "heatmap.h"
#include "image.h"
#include "import.h"
#include "render_job.h"
#include "template.h"
#include "tool.h"

/* The value of option argv[*i] (advancing *i), or NULL with a usage message. */
static const char *value(int argc, char **argv, int *i)
{
    if (*i + 1 >= argc) {
        tool_error("%s needs a value", argv[*i]);
        return NULL;
    }
    return argv[++*i];
}

static int usage_synth(FILE *f)
{
    fprintf(f, "usage: facerender synth -o SCAN.fsg [--rows R] [--cols C] [--seed S] [--noise SIGMA]\n"
               "                        [--missing FRACTION] [--landmarks LANDMARKS.fsl]\n");
    return f == stdout ? TOOL_EXIT_OK : TOOL_EXIT_USAGE;
}

static fsp_result write_scan(const void *o, fsp_sink_fn s, void *u)
{
    return fsp_scan_write(o, s, u);
}
static fsp_result write_landmarks(const void *o, fsp_sink_fn s, void *u)
{
    return fsp_landmarks_write(o, s, u);
}

int cmd_synth(int argc, char **argv)
{
    fsp_scan *scan;
    fsp_synth_desc d = { 0, 0, 0, 0, 0 };
    int rc;
    fsp_landmarks lm;
    const char *out = NULL, *lmout = NULL, *v;
    int i;
    long n;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help"))
            return usage_synth(stdout);
        if (!strcmp(argv[i], "-o")) {
            if (!(out = value(argc, argv, &i)))
                return usage_synth(stderr);
        } else if (!strcmp(argv[i], "--landmarks")) {
            if (!(lmout = value(argc, argv, &i)))
                return usage_synth(stderr);
        } else if (!strcmp(argv[i], "--rows") || !strcmp(argv[i], "--cols")) {
            int rows = !strcmp(argv[i], "--rows");
            if (!(v = value(argc, argv, &i)))
                return usage_synth(stderr);
            if (tool_parse_int(v, 8, rows ? FSP_SCAN_MAX_ROWS : FSP_SCAN_MAX_COLS, &n) != 0) {
                tool_error("%s: '%s' is not an integer in 8..%d", argv[i - 1], v,
                           rows ? FSP_SCAN_MAX_ROWS : FSP_SCAN_MAX_COLS);
                return TOOL_EXIT_USAGE;
            }
            if (rows)
                d.rows = (int)n;
            else
                d.cols = (int)n;
        } else if (!strcmp(argv[i], "--seed")) {
            if (!(v = value(argc, argv, &i)))
                return usage_synth(stderr);
            if (tool_parse_int(v, 0, 0x7fffffffL, &n) != 0) {
                tool_error("--seed: '%s' is not a non-negative integer", v);
                return TOOL_EXIT_USAGE;
            }
            d.seed = (uint64_t)n;
        } else if (!strcmp(argv[i], "--noise") || !strcmp(argv[i], "--missing")) {
            double x;
            int noise = !strcmp(argv[i], "--noise");
            if (!(v = value(argc, argv, &i)))
                return usage_synth(stderr);
            if (tool_parse_real(v, &x) != 0 || x < 0 || (!noise && x > 0.5)) {
                tool_error("%s: '%s' is not a number in %s", argv[i - 1], v,
                           noise ? "[0, inf)" : "[0, 0.5]");
                return TOOL_EXIT_USAGE;
            }
            if (noise)
                d.noise = x;
            else
                d.missing = x;
        } else {
            tool_error("synth: unknown option '%s'", argv[i]);
            return usage_synth(stderr);
        }
    }
    if (!out) {
        tool_error("synth: -o SCAN.fsg is required");
        return usage_synth(stderr);
    }
    {
        const char *outs[2];
        outs[0] = out;
        outs[1] = lmout;
        if ((rc = tool_check_files(outs, 2, NULL, 0)) != 0)
            return rc;
    }
    if (!(scan = tool_scan_new(d.rows ? d.rows : 200, d.cols ? d.cols : 200)))
        return TOOL_EXIT_FAIL;
    if (fsp_synth_face(scan, &lm, &d) != FSP_OK) {
        tool_error("synth: bad parameters");
        free(scan);
        return TOOL_EXIT_USAGE;
    }
    {
        /* the grid and its landmarks as one: neither is left without the other */
        tool_out so, lo, *both[2];
        rc = tool_check_scan_finite(scan, out) != 0 || tool_save_begin(&so, out, write_scan, scan) != 0;
        if (!rc && lmout && tool_save_begin(&lo, lmout, write_landmarks, &lm) != 0) {
            tool_out_abort(&so);
            rc = 1;
        }
        both[0] = &so;
        both[1] = &lo;
        rc = rc || tool_out_commit_all(both, lmout ? 2 : 1) != 0;
    }
    free(scan);
    return rc ? TOOL_EXIT_FAIL : TOOL_EXIT_OK;
}

/* ---- fit and eval ---- */

/* Rounds of parameter correction of a pinned fit when --correct is not given. */
#define FIT_PINNED_CORRECTIONS 3

typedef struct fit_opts {
    const char *scan, *mask, *out, *landmarks, *texture, *texture_out;
    const char *template_path, *template_out; /* --template, --write-template */
    fsp_param_kind param;
    int param_given, corrections, corrections_given, json, quiet;
    double smooth, hold;
    fsp_fit_path path;
    int mesh;                 /* the input is a mesh: import it first */
    int detect;               /* pinned with automatically found points */
    tool_import_opts import;  /* the import's options (mesh input) */
    int import_given;         /* an import option was given */
    fit_refine_opts refine;   /* --refine, --levels */
    const char *heatmap;      /* eval: the distances as a picture */
    double heatmap_max;       /* its scale's top; 0: the default */
} fit_opts;

/* The points the pinned fit used, and where the mask put them (for --json). */
typedef struct fit_points {
    int have;
    fsp_landmarks lm;
    fsp_real scan_xyz[FSP_FEATURE_COUNT][3]; /* the scan at the points (bilinear) */
    int on_scan[FSP_FEATURE_COUNT];          /* 0: no sample under the point (an eye modelled
                                              * as a hole): scan_xyz and its error unknown */
    fsp_real mask_xyz[FSP_FEATURE_COUNT][3]; /* the mask at the Greville values */
} fit_points;

static fit_points g_points;

/* What the import of a mesh found (for --json). */
static tool_import_info g_import;
static int g_imported;

/* The mouth trim the written mask has (fit_mouth.h). */
static fit_mouth_report g_mouth;
/* and its eye trims (fit_eyes.h) */
static fit_eye_report g_eyes;

/* v as a JSON number when known, else null. */
static void json_number_or_null(int known, double v)
{
    if (known)
        printf("%.9g", v);
    else
        printf("null");
}

/* s as a JSON string: quotes, backslashes and control bytes escaped. */
static void json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            fprintf(f, "\\%c", c);
        else if (c < 0x20 || c == 0x7f)
            fprintf(f, "\\u%04x", c);
        else
            fputc(c, f);
    }
    fputc('"', f);
}

/* The base fit's figures when the written mask is refined (its own are rep.errors). */
static const fsp_fit_errors *g_base_errors;

/* The parameters the run used: the options' kind, or pinned where the default registration
 * refused the head (g_param_note says why); the registration's figures when registered. */
static fsp_param_kind g_param_used;
static char g_param_note[256];
static fsp_register_report g_register;

/* The registration's lines of --json and the text report: none for other kinds. */
static void print_registration(const fit_opts *o, int json)
{
    const fsp_register_report *g = &g_register;
    if (json && g_param_used == FSP_PARAM_REGISTERED) {
        printf("\"template\": ");
        json_string(stdout, o->template_path ? o->template_path : "built-in");
        printf(", \"registration\": {\"cost_before\": %.9g, \"cost_after\": %.9g, \"scale\": %.9g, "
               "\"max_shift\": %.9g, \"rms_shift\": %.9g}, ",
               g->cost_before, g->cost_after, g->scale, g->max_shift, g->rms_shift);
    } else if (json && g_param_note[0]) {
        printf("\"param_note\": ");
        json_string(stdout, g_param_note);
        printf(", ");
    } else if (!json && g_param_used == FSP_PARAM_REGISTERED) {
        printf("template     %s\nregistered   feature cost %.4g -> %.4g, correction largest %.3g, rms %.3g knot spans\n",
               o->template_path ? o->template_path : tool_template_builtin, g->cost_before, g->cost_after,
               g->max_shift, g->rms_shift);
    } else if (!json && g_param_note[0]) {
        printf("             (the default, registered, fell back to pinned: %s)\n", g_param_note);
    }
}

static void print_errors_json(const fsp_fit_errors *e)
{
    printf("\"rms\": %.9g, \"max\": %.9g, \"rms_closest\": %.9g, \"max_closest\": %.9g", e->rms,
           e->max, e->rms_closest, e->max_closest);
}

static const char *smooth_mode(const fit_opts *o)
{
    return o->smooth == FSP_FIT_SMOOTH_AUTO ? "auto" : o->smooth < 0 ? "none" : "fixed";
}

static void print_report(const fit_opts *o, const fsp_fit_report *rep, double ms, int fit)
{
    int k;
    const char *path = rep->path == FSP_FIT_SEPARABLE ? "separable" : "general";
    if (o->json) {
        printf("{\"points\": %d, \"param\": \"%s\", ", rep->points, fsp_param_kind_name(g_param_used));
        print_registration(o, 1);
        if (fit)
            printf("\"path\": \"%s\", \"smooth_mode\": \"%s\", \"smooth\": %.9g, \"undetermined\": %d, "
                   "\"min_pivot\": %.9g, \"floored\": %d, \"min_coverage\": %.9g, ",
                   path, smooth_mode(o), rep->smooth, rep->undetermined, rep->min_pivot, rep->floored,
                   rep->min_coverage);
        print_errors_json(&rep->errors);
        printf(", \"corrections\": %d", rep->corrections);
        if (fit)
            printf(", \"coarse_rounds\": %d", rep->coarse_rounds);
        if (g_imported) {
            printf(", \"texture\": ");
            if (g_import.texture_source == TOOL_TEXTURE_NONE) {
                printf("null");
            } else {
                printf("{\"image\": ");
                json_string(stdout, g_import.texture);
                printf(", \"source\": \"%s\"", g_import.texture_source == TOOL_TEXTURE_OPTION
                                                     ? "option" : "material");
                if (g_import.texture_source == TOOL_TEXTURE_MATERIAL) {
                    printf(", \"mtl\": ");
                    json_string(stdout, g_import.mtl);
                    printf(", \"material\": ");
                    json_string(stdout, g_import.material);
                }
                printf(", \"size\": [%d, %d], \"file_size\": [%d, %d]}", g_import.texture_width,
                       g_import.texture_height, g_import.texture_file_width,
                       g_import.texture_file_height);
            }
        }
        if (g_imported && !g_import.legacy) {
            const fsp_head_frame *f = &g_import.frame;
            printf(", \"frame\": {\"origin\": [%.9g, %.9g, %.9g], \"x\": [%.9g, %.9g, %.9g], "
                   "\"y\": [%.9g, %.9g, %.9g], \"z\": [%.9g, %.9g, %.9g]}",
                   f->origin[0], f->origin[1], f->origin[2], f->x[0], f->x[1], f->x[2], f->y[0],
                   f->y[1], f->y[2], f->z[0], f->z[1], f->z[2]);
            printf(", \"window\": {\"y_top\": %.9g, \"y_bottom\": %.9g, \"theta0\": %.9g, "
                   "\"theta1\": %.9g}",
                   g_import.window.y_top, g_import.window.y_bottom, g_import.window.theta0,
                   g_import.window.theta1);
            printf(", \"cavity\": %d", g_import.cavity);
        }
        if (g_points.have) {
            const fit_points *p = &g_points;
            fsp_real eye = 0;
            int f, j, eyes = p->on_scan[FSP_LEFT_EYE] && p->on_scan[FSP_RIGHT_EYE];
            for (j = 0; j < 3; j++)
                eye += (p->scan_xyz[FSP_LEFT_EYE][j] - p->scan_xyz[FSP_RIGHT_EYE][j]) *
                       (p->scan_xyz[FSP_LEFT_EYE][j] - p->scan_xyz[FSP_RIGHT_EYE][j]);
            eye = sqrt(eye);
            /* a point with no scan under it has no scan position and no error: null, not 0;
             * without both eyes on the scan, no eye distance to measure errors in */
            printf(", \"landmarks\": {\"source\": \"%s\", \"eye_distance\": ",
                   o->detect ? "detected" : "file");
            json_number_or_null(eyes && eye > 0, eye);
            for (f = 0; f < FSP_FEATURE_COUNT; f++) {
                fsp_real dd = 0;
                for (j = 0; j < 3; j++)
                    dd += (p->mask_xyz[f][j] - p->scan_xyz[f][j]) * (p->mask_xyz[f][j] - p->scan_xyz[f][j]);
                printf(", \"%s\": {\"row\": %.9g, \"col\": %.9g, \"xyz\": ",
                       fsp_feature_name((fsp_feature)f), p->lm.row[f], p->lm.col[f]);
                if (p->on_scan[f])
                    printf("[%.9g, %.9g, %.9g]", p->scan_xyz[f][0], p->scan_xyz[f][1], p->scan_xyz[f][2]);
                else
                    printf("null");
                printf(", \"mask_xyz\": [%.9g, %.9g, %.9g], \"mask_error\": ", p->mask_xyz[f][0],
                       p->mask_xyz[f][1], p->mask_xyz[f][2]);
                json_number_or_null(p->on_scan[f] && eyes && eye > 0, eyes && eye > 0 ? sqrt(dd) / eye : 0);
                printf("}");
            }
            if (o->detect && tool_detect_last()) {
                const tool_detection *d = tool_detect_last();
                printf(", \"detector\": \"%s\"", tool_detector_name(d->used));
                for (f = 0; f <= FSP_FEATURE_COUNT; f++)
                    printf("%s%.3g", f ? ", " : ", \"confidence\": [", d->found.confidence[f]);
                printf("]");
                if (d->has68) {
                    printf(", \"score\": %.3g, \"points68\": [", d->score);
                    for (j = 0; j < 68; j++)
                        printf("%s[%.6g, %.6g, %.9g, %.9g, %.9g]", j ? ", " : "", d->p68[j][0], d->p68[j][1],
                               d->p68[j][2], d->p68[j][3], d->p68[j][4]);
                    printf("], \"confidence68\": [");
                    for (j = 0; j < 68; j++)
                        printf("%s%.3g", j ? ", " : "", d->conf68[j]);
                    printf("]");
                }
            }
            printf("}");
        }
        if (fit) {
            printf(", \"rounds\": [");
            for (k = 0; k <= rep->corrections; k++) {
                printf("%s{", k ? ", " : "");
                print_errors_json(&rep->round[k]);
                printf("}");
            }
            printf("], \"ms\": %.4f", ms);
            fit_mouth_print(1, &g_mouth);
            fit_eye_print(1, &g_eyes);
            fit_refine_print(1, g_base_errors);
        }
        printf("}\n");
        return;
    }
    printf("points       %d\nparam        %s\n", rep->points, fsp_param_kind_name(g_param_used));
    print_registration(o, 0);
    if (fit) {
        printf("path         %s\n", path);
        printf("smooth       %g   (%s: ", rep->smooth, smooth_mode(o));
        if (rep->undetermined)
            printf("%d of the %d control points not decided by the data", rep->undetermined,
                   FSP_MASK_CPS);
        else
            printf("the data decide every control point");
        if (rep->floored)
            printf("; the floor holds the %d whose supports the data barely cover smooth", rep->floored);
        printf(")\n");
    }
    printf("rms          %.6g\nmax          %.6g\nrms_closest  %.6g\nmax_closest  %.6g\n",
           rep->errors.rms, rep->errors.max, rep->errors.rms_closest, rep->errors.max_closest);
    if (fit) {
        printf("corrections  %d", rep->corrections);
        if (rep->corrections > 0)
            printf("   (the first with a coarse stage of %d rounds)", rep->coarse_rounds);
        printf("\n");
        for (k = 0; k <= rep->corrections && rep->corrections > 0; k++)
            printf("  round %d    rms %.6g  rms_closest %.6g  max_closest %.6g\n", k,
                   rep->round[k].rms, rep->round[k].rms_closest, rep->round[k].max_closest);
        printf("ms           %.3f   (assembling and solving, corrections included)\n", ms);
        fit_mouth_print(0, &g_mouth);
        fit_eye_print(0, &g_eyes);
        fit_refine_print(0, g_base_errors);
    }
}

static int usage_fit(FILE *f, int eval)
{
    if (eval)
        fprintf(f, "usage: facerender eval MASK.fsm SCAN.fsg [--param equidistant|chord|pinned|registered]\n"
                   "                       [--template FILE.fst]\n"
                   "                       [--landmarks FILE.fsl] [--json]\n"
                   "                       [--heatmap OUT.png [--heatmap-max D]] [--quiet]\n"
                   "With --landmarks the parameters are registered by default, as fit's are.\n"
                   "--heatmap draws each sample's distance to the mask on the scan, 0 (violet) to D\n"
                   "(yellow) in the scan's units; D defaults to the 99th percentile of the distances.\n");
    else
        fprintf(f, "usage: facerender fit SCAN.fsg|MESH -o MASK.fsm [--param equidistant|chord|pinned|registered]\n"
                   "                      [--landmarks FILE.fsl] [--correct N] [--path auto|separable|general]\n"
                   "                      [--template FILE.fst] [--write-template FILE.fst]\n"
                   "                      [--smooth auto|LAMBDA] [--hold RADIUS]\n"
                   "                      [--texture IMAGE | --texture-out IMAGE.png] [--json]\n"
                   "                      [--region auto|whole|R0:R1,C0:C1] [--rows R] [--cols C]\n"
                   "                      [--axis X Z | --axis auto] [--no-material] [--quiet]\n"
                   "                      [--refine none|mouth|eyes|mouth,eyes] [--levels 1|2]\n"
                   "                      [--detector dlib|geometric|auto] [--refine-points none|eyes|mouth|nose|all]\n"
                   "                      (MESH: .obj .ply .vtk [.gz]; a stage bar on a terminal)\n"
                   "With --landmarks, or a mesh, the parameters are registered (the default) or pinned;\n"
                   "those fits do 3 rounds of parameter correction unless\n"
                   "--correct says otherwise. --smooth auto (the default) fits without the smoothness\n"
                   "term when the data decide every control point, with lambda %g where they do not,\n"
                   "and refuses a fit the data decide too little; --smooth LAMBDA insists, --smooth 0\n"
                   "turns the term off (gaps then fail).\n"
                   "Registered: the pinned parameters corrected by registering the head to the\n"
                   "built-in template (data/share/ict.fst: the ICT-FaceKit generic head) or --template\n"
                   "FILE.fst, so that brows, lids, nose and chin land where they do on it; where the\n"
                   "default registration refuses a head, the fit is pinned and says why (--json:\n"
                   "\"param_note\"); --param registered makes that an error, --param pinned skips it.\n"
                   "--write-template FILE.fst writes a pinned fit's head as a template.\n%s\n", FSP_FIT_SMOOTH_DEFAULT, tool_detector_help());
    return f == stdout ? TOOL_EXIT_OK : TOOL_EXIT_USAGE;
}

/* 1 when the relative path p has a ".." component: it would name a file outside the
 * folder it is taken from. */
static int leaves_folder(const char *p)
{
    while (*p) {
        size_t n = strcspn(p, "/");
        if (n == 2 && p[0] == '.' && p[1] == '.')
            return 1;
        p += n;
        while (*p == '/')
            p++;
    }
    return 0;
}

static int parse_fit_args(fit_opts *o, int argc, char **argv, int eval)
{
    int i, pos = 0;
    const char *v;
    long n;
    memset(o, 0, sizeof *o);
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help"))
            return usage_fit(stdout, eval) + 100;
        if (!eval && (!strcmp(a, "--region") || !strcmp(a, "--rows") || !strcmp(a, "--cols") ||
                      !strcmp(a, "--axis") || !strcmp(a, "--no-material"))) {
            if (tool_import_option(&o->import, argc, argv, &i) < 0)
                return TOOL_EXIT_USAGE;
            o->import_given = 1;
        } else if (!eval && (n = fit_refine_option(&o->refine, argc, argv, &i)) != 0) {
            if (n < 0)
                return TOOL_EXIT_USAGE;
        } else if (!eval && (!strcmp(a, "--detector") || !strcmp(a, "--refine-points"))) {
            if (tool_detect_option(argc, argv, &i) < 0)
                return TOOL_EXIT_USAGE;
        } else if (!strcmp(a, "--json")) {
            o->json = 1;
        } else if (!strcmp(a, "--heatmap") && eval) {
            if (!(o->heatmap = value(argc, argv, &i)))
                return TOOL_EXIT_USAGE;
        } else if (!strcmp(a, "--heatmap-max") && eval) {
            double x;
            if (!(v = value(argc, argv, &i)))
                return TOOL_EXIT_USAGE;
            if (tool_parse_real(v, &x) != 0 || !(x > 0) || !isfinite(x)) {
                tool_error("--heatmap-max: '%s' is not a positive number", v);
                return TOOL_EXIT_USAGE;
            }
            o->heatmap_max = x;
        } else if (!strcmp(a, "--quiet") || (!strcmp(a, "-q") && eval)) {
            o->quiet = 1;
        } else if (!strcmp(a, "-o") && !eval) {
            if (!(o->out = value(argc, argv, &i)))
                return TOOL_EXIT_USAGE;
        } else if (!strcmp(a, "--landmarks")) {
            if (!(o->landmarks = value(argc, argv, &i)))
                return TOOL_EXIT_USAGE;
        } else if (!strcmp(a, "--texture") && !eval) {
            if (!(o->texture = value(argc, argv, &i)))
                return TOOL_EXIT_USAGE;
        } else if (!strcmp(a, "--texture-out") && !eval) {
            if (!(o->texture_out = value(argc, argv, &i)))
                return TOOL_EXIT_USAGE;
            if (o->texture_out[0] == '/' || strlen(o->texture_out) >= FSP_PATH_MAX ||
                strlen(o->texture_out) < 5 || strcasecmp(o->texture_out + strlen(o->texture_out) - 4, ".png")) {
                tool_error("--texture-out: '%s' must be a relative .png path (it is written beside the mask)",
                           o->texture_out);
                return TOOL_EXIT_USAGE;
            }
            if (leaves_folder(o->texture_out)) {
                tool_error("--texture-out: '%s' leaves the mask's folder: the image is named from the "
                           "mask's folder and stays in it or below (no '..')", o->texture_out);
                return TOOL_EXIT_USAGE;
            }
        } else if (!strcmp(a, "--param")) {
            if (!(v = value(argc, argv, &i)))
                return TOOL_EXIT_USAGE;
            if (fsp_param_kind_parse(v, &o->param) != FSP_OK) {
                tool_error("--param: '%s' is not one of equidistant, chord, pinned, registered", v);
                return TOOL_EXIT_USAGE;
            }
            o->param_given = 1;
        } else if (!strcmp(a, "--template")) {
            if (!(o->template_path = value(argc, argv, &i)))
                return TOOL_EXIT_USAGE;
        } else if (!strcmp(a, "--write-template") && !eval) {
            if (!(o->template_out = value(argc, argv, &i)))
                return TOOL_EXIT_USAGE;
        } else if (!strcmp(a, "--correct") && !eval) {
            if (!(v = value(argc, argv, &i)))
                return TOOL_EXIT_USAGE;
            if (tool_parse_int(v, 0, FSP_FIT_MAX_CORRECTIONS, &n) != 0) {
                tool_error("--correct: '%s' is not an integer in 0..%d", v, FSP_FIT_MAX_CORRECTIONS);
                return TOOL_EXIT_USAGE;
            }
            o->corrections = (int)n;
            o->corrections_given = 1;
        } else if ((!strcmp(a, "--smooth") || !strcmp(a, "--hold")) && !eval) {
            int smooth = !strcmp(a, "--smooth");
            double x;
            if (!(v = value(argc, argv, &i)))
                return TOOL_EXIT_USAGE;
            if (smooth && !strcmp(v, "auto")) {
                o->smooth = FSP_FIT_SMOOTH_AUTO;
                continue;
            }
            if (tool_parse_real(v, &x) != 0 || !(x >= 0) || x > (smooth ? 1e6 : 20)) {
                tool_error("%s: '%s' is not %sa number in [0, %s]", a, v, smooth ? "auto or " : "",
                           smooth ? "1e6" : "20");
                return TOOL_EXIT_USAGE;
            }
            /* 0 means none here; the library reads 0 as auto (smooth) or its default (hold) */
            if (smooth)
                o->smooth = x > 0 ? x : FSP_FIT_SMOOTH_NONE;
            else
                o->hold = x > 0 ? x : -1;
        } else if (!strcmp(a, "--path") && !eval) {
            if (!(v = value(argc, argv, &i)))
                return TOOL_EXIT_USAGE;
            if (!strcmp(v, "auto"))
                o->path = FSP_FIT_AUTO;
            else if (!strcmp(v, "separable"))
                o->path = FSP_FIT_SEPARABLE;
            else if (!strcmp(v, "general"))
                o->path = FSP_FIT_GENERAL;
            else {
                tool_error("--path: '%s' is not one of auto, separable, general", v);
                return TOOL_EXIT_USAGE;
            }
        } else if (a[0] == '-' && a[1]) {
            tool_error("%s: unknown option '%s'", eval ? "eval" : "fit", a);
            return TOOL_EXIT_USAGE;
        } else if (eval && pos == 0) {
            o->mask = a;
            pos++;
        } else if (pos == (eval ? 1 : 0)) {
            o->scan = a;
            pos++;
        } else {
            tool_error("%s: unexpected argument '%s'", eval ? "eval" : "fit", a);
            return TOOL_EXIT_USAGE;
        }
    }
    if (o->heatmap_max > 0 && !o->heatmap) {
        tool_error("eval: --heatmap-max sets the scale of --heatmap OUT.png");
        return TOOL_EXIT_USAGE;
    }
    if (!o->scan || (eval && !o->mask) || (!eval && !o->out)) {
        tool_error(eval ? "eval: MASK.fsm and SCAN.fsg are required"
                        : "fit: SCAN.fsg and -o MASK.fsm are required");
        return TOOL_EXIT_USAGE;
    }
    o->mesh = !eval && tool_is_mesh_path(o->scan);
    if (!eval && fit_refine_defaults(&o->refine, o->mesh) != 0)
        return TOOL_EXIT_USAGE;
    if (o->import_given && !o->mesh) {
        tool_error("fit: --region, --rows, --cols and --axis import a mesh; '%s' is a grid", o->scan);
        return TOOL_EXIT_USAGE;
    }
    if (o->mesh && o->import.legacy && o->import.region != TOOL_REGION_AUTO) {
        tool_error("fit: --region cuts the head scanner's grid; --axis scans about the mesh's "
                   "own y axis instead: give one of them");
        return TOOL_EXIT_USAGE;
    }
    /* A mesh, or a grid with --landmarks, is fitted registered by default (pinned by the
     * points of --landmarks, or found, and registered to the built-in template); the
     * template --write-template writes is a pinned fit's. */
    if (!o->param_given)
        o->param = !o->landmarks && !o->mesh ? FSP_PARAM_EQUIDISTANT
                   : o->template_out         ? FSP_PARAM_PINNED
                                             : FSP_PARAM_REGISTERED;
    /* Correction keeps the pinning and costs a few general fits: on for pinned fits. */
    if (!o->corrections_given && (o->param == FSP_PARAM_PINNED || o->param == FSP_PARAM_REGISTERED))
        o->corrections = FIT_PINNED_CORRECTIONS;
    if (o->template_path && o->param != FSP_PARAM_REGISTERED) {
        tool_error("--template: applies to registered parameters only (the default with --landmarks or a mesh)");
        return TOOL_EXIT_USAGE;
    }
    if (o->template_out && o->param != FSP_PARAM_PINNED) {
        tool_error("--write-template: writes the template of a pinned fit (--param pinned)");
        return TOOL_EXIT_USAGE;
    }
    if (o->mesh) {
        /* The mesh's texture colours the scan; the mask gets the scan's colours. */
        o->import.texture = o->texture;
        o->texture = NULL;
    }
    if (o->texture && o->texture_out) {
        tool_error("fit: --texture and --texture-out exclude each other");
        return TOOL_EXIT_USAGE;
    }
    o->detect = (o->param == FSP_PARAM_PINNED || o->param == FSP_PARAM_REGISTERED) && !o->landmarks;
    if (o->detect && eval) {
        tool_error("--param %s needs --landmarks FILE.fsl", fsp_param_kind_name(o->param));
        return TOOL_EXIT_USAGE;
    }
    return 0;
}

/* The fit's error figures are printed and go into JSON: refuse a run that made them nan. */
static int errors_finite(const fsp_fit_report *rep, const char *scan)
{
    const fsp_fit_errors *e = &rep->errors;
    if (!isfinite(e->rms) || !isfinite(e->max) || !isfinite(e->rms_closest) ||
        !isfinite(e->max_closest)) {
        tool_error("%s: the fit's errors are not finite (rms = %g, max = %g); nothing written",
                   scan, e->rms, e->max);
        return -1;
    }
    return 0;
}

/* Heap scan and parameters of the one fit or eval a run does (reachable until exit). */
static fsp_scan *g_scan;
static fsp_params *g_params;

/* "head_texture.png" for "dir/head.fsm": the colour image written beside the mask. */
static const char *mesh_texture_name(const char *out)
{
    static char name[FSP_PATH_MAX];
    const char *slash = strrchr(out, '/'), *base = slash ? slash + 1 : out;
    size_t n = strlen(base);
    if (n > 4 && !strcasecmp(base + n - 4, ".fsm"))
        n -= 4;
    if (n > sizeof name - 13)
        n = sizeof name - 13;
    snprintf(name, sizeof name, "%.*s_texture.png", (int)n, base);
    return name;
}

/* The points on the scan, and the mask at their Greville values. */
static void locate_points(fit_points *p, const fsp_mask *mask, const fsp_scan *scan)
{
    int f, k;
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        int r, c;
        fsp_real pt[FSP_MASK_DIM];
        fsp_feature_cp((fsp_feature)f, &r, &c);
        p->on_scan[f] = fsp_scan_point(scan, p->lm.row[f], p->lm.col[f], p->scan_xyz[f]);
        /* control point (row r, col c) peaks at its Greville values u = r - 1, w = c - 1 */
        fsp_mask_eval(mask, (fsp_real)(r - 1), (fsp_real)(c - 1), pt, NULL, NULL);
        for (k = 0; k < 3; k++)
            p->mask_xyz[f][k] = pt[k];
    }
}

static fsp_result write_tpl(const void *t, fsp_sink_fn sink, void *user)
{
    return fsp_template_write(t, sink, user);
}

/* --write-template: the scan's features under its pinned parameters, made with the
 * parameters (its errors are the points' and the scan's) and written with the mask. */
static fsp_template g_template_out;

static int make_template(const fit_opts *o, const fsp_landmarks *lm)
{
    fsp_template *tpl = &g_template_out;
    fsp_diag diag = { 0, 0, -1, "", "" };
    size_t size = fsp_register_workspace_size(g_scan->rows, g_scan->cols);
    void *work = malloc(size);
    fsp_result r;
    if (!work) {
        tool_error("out of memory");
        return -1;
    }
    r = fsp_template_from_scan(tpl, g_scan, g_params, lm, work, size, &diag);
    free(work);
    if (r != FSP_OK) {
        tool_report(o->scan, r, &diag);
        return -1;
    }
    return 0;
}

/* The 68 points the mouth and eye trims follow: this fit's detection's when it has them, else the
 * import's (its coarse grid's, in the same head frame), else none. */
static const tool_detection *mouth_points(const fit_opts *o)
{
    const tool_detection *d = o->detect ? tool_detect_last() : NULL;
    if (d && d->has68 && d->used == TOOL_DETECTOR_DLIB)
        return d;
    return g_imported && g_import.have_landmarks ? &g_import.coarse_det : NULL;
}

/* Whether the mouth is open: a mesh's import decided it (and cut the cavity then); a grid
 * given as a file by this fit's detection, by the same rule. */
static int mouth_open(const fit_opts *o)
{
    if (o->mesh)
        return g_imported && g_import.mouth_open;
    return tool_mouth_open(o->detect ? tool_detect_last() : NULL, NULL, NULL);
}

/* Parameters for the loaded scan as the options say; 0 on success. */
static int make_params(const fit_opts *o)
{
    fsp_diag diag = { 0, 0, -1, "", "" };
    fsp_result r;
    fsp_landmarks lm;
    if (!(g_params = tool_params_new(g_scan->rows, g_scan->cols)))
        return -1;
    if (o->param == FSP_PARAM_PINNED || o->param == FSP_PARAM_REGISTERED) {
        if (o->detect ? tool_detect_landmarks(&lm, g_scan, o->scan, tool_import_hint(&o->import, o->mesh)) != 0
                      : tool_load_landmarks(&lm, o->landmarks) != 0)
            return -1;
        g_param_used = o->param;
        if (o->param == FSP_PARAM_REGISTERED) {
            /* asked for, a refusal is an error; by default, the fit falls back to pinned */
            int st = tool_param_registered(g_params, g_scan, &lm, o->template_path, NULL, &g_register,
                                           o->detect ? o->scan : o->landmarks,
                                           o->param_given ? NULL : g_param_note, sizeof g_param_note);
            if (st < 0)
                return -1;
            if (st > 0) {
                g_param_used = FSP_PARAM_PINNED;
                if (!o->quiet)
                    tool_error("warning: %s: %s; pinned parameters instead", o->detect ? o->scan : o->landmarks,
                               g_param_note);
            }
        }
        if (g_param_used == FSP_PARAM_PINNED) {
            r = fsp_param_pinned(g_params, g_scan, &lm, &diag);
            if (r != FSP_OK) {
                tool_report(o->detect ? o->scan : o->landmarks, r, &diag);
                return -1;
            }
        }
        if (o->template_out && make_template(o, &lm) != 0)
            return -1;
        g_points.have = 1;
        g_points.lm = lm;
        return 0;
    }
    g_param_used = o->param;
    r = o->param == FSP_PARAM_CHORD ? fsp_param_chord(g_params, g_scan)
                                    : fsp_param_equidistant(g_params, g_scan);
    if (r != FSP_OK) {
        tool_error("%s: %s parameters: %s", o->scan, fsp_param_kind_name(o->param),
                   fsp_result_string(r));
        return -1;
    }
    return 0;
}

/* The written mask's error figures when it is refined: fsp_fit_errors_compute's (what
 * `eval` gives for this mask, scan and parameters) over ERR_CHUNKS bands of rows with
 * equal numbers of valid samples. The main thread takes bands once the refinement is
 * done, and the error run below joins it when its own fit is: whoever is free first
 * works, and the bands' figures combine in band order, so the figures do not depend on
 * which thread measured what (the sums run in another order than one pass over the grid:
 * the last digits can differ from eval's). */
#define ERR_CHUNKS 16

typedef struct refined_share {
    pthread_mutex_t lock;
    pthread_cond_t ready_cv;
    int ready;                  /* the mask is final: bands may be taken (under lock) */
    int next, nchunks;          /* the next band to take, how many (0: none to measure) */
    const fsp_mask *mask;
    const fsp_scan *scan;
    const fsp_params *params;
    int row[ERR_CHUNKS + 1];    /* band k is rows row[k] .. row[k + 1] - 1 */
    fsp_fit_errors e[ERR_CHUNKS];
} refined_share;

/* Splits the rows into bands of about equal valid samples. */
static void share_init(refined_share *sh, const fsp_scan *scan, const fsp_params *params)
{
    int r, k = 0, seen = 0, total = fsp_scan_count_valid(scan);
    memset(sh, 0, sizeof *sh);
    pthread_mutex_init(&sh->lock, NULL);
    pthread_cond_init(&sh->ready_cv, NULL);
    sh->scan = scan;
    sh->params = params;
    sh->row[0] = 0;
    for (r = 0; r < scan->rows && k < ERR_CHUNKS - 1; r++) {
        int c;
        for (c = 0; c < scan->cols; c++)
            seen += scan->valid[(size_t)r * (size_t)scan->cols + (size_t)c] != 0;
        if ((double)seen * ERR_CHUNKS >= (double)total * (k + 1))
            sh->row[++k] = r + 1;
    }
    while (k < ERR_CHUNKS)
        sh->row[++k] = scan->rows; /* the last band ends at the last row; bands past it are empty */
}

/* Publishes the final mask (NULL: nothing to measure) to whoever waits for bands. */
static void share_publish(refined_share *sh, const fsp_mask *mask)
{
    pthread_mutex_lock(&sh->lock);
    sh->mask = mask;
    sh->nchunks = mask ? ERR_CHUNKS : 0;
    sh->ready = 1;
    pthread_cond_broadcast(&sh->ready_cv);
    pthread_mutex_unlock(&sh->lock);
}

/* Measures bands until none is left (waiting for the mask first). */
static void share_work(refined_share *sh)
{
    for (;;) {
        int k;
        fsp_scan sc;
        fsp_params pa;
        size_t off;
        fsp_fit_errors e;
        pthread_mutex_lock(&sh->lock);
        while (!sh->ready)
            pthread_cond_wait(&sh->ready_cv, &sh->lock);
        k = sh->next < sh->nchunks ? sh->next++ : -1;
        pthread_mutex_unlock(&sh->lock);
        if (k < 0)
            return;
        memset(&e, 0, sizeof e);
        if (sh->row[k + 1] > sh->row[k]) {
            off = (size_t)sh->row[k] * (size_t)sh->scan->cols;
            sc = *sh->scan;
            sc.rows = sh->row[k + 1] - sh->row[k];
            sc.capacity = sc.rows * sc.cols;
            sc.xyz = sh->scan->xyz + off;
            sc.rgb = sh->scan->rgb ? sh->scan->rgb + off : NULL;
            sc.valid = sh->scan->valid + off;
            pa = *sh->params;
            pa.rows = sc.rows;
            pa.uw = sh->params->uw + off;
            if (pa.separable && pa.u_row)
                pa.u_row = sh->params->u_row + sh->row[k];
            fsp_fit_errors_compute(&e, sh->mask, &sc, &pa, 0);
        }
        sh->e[k] = e; /* band k is this thread's alone */
    }
}

/* The bands' figures as one (after every band is measured and the threads joined). */
static void share_combine(fsp_fit_errors *e, refined_share *sh)
{
    double sum = 0, sumc = 0;
    int k, n = 0;
    memset(e, 0, sizeof *e);
    for (k = 0; k < ERR_CHUNKS; k++) {
        int nk = 0, r, c;
        for (r = sh->row[k]; r < sh->row[k + 1]; r++)
            for (c = 0; c < sh->scan->cols; c++)
                nk += sh->scan->valid[(size_t)r * (size_t)sh->scan->cols + (size_t)c] != 0;
        sum += (double)nk * sh->e[k].rms * sh->e[k].rms;
        sumc += (double)nk * sh->e[k].rms_closest * sh->e[k].rms_closest;
        e->max = fmax(e->max, sh->e[k].max);
        e->max_closest = fmax(e->max_closest, sh->e[k].max_closest);
        n += nk;
    }
    e->rms = n ? sqrt(sum / n) : 0;
    e->rms_closest = n ? sqrt(sumc / n) : 0;
}

/* The base fit's error figures (report.errors and the rounds), measured beside the
 * refinement: the fit hands each round's surface and parameters to round_post
 * (fsp_fit_desc.round_fn), which copies them, and once the fit has returned a thread
 * measures the rounds in order as fsp_fit_grid would (fsp_fit_errors_compute at the
 * round's parameters), while the main thread refines. Then it helps measure the written
 * mask (share_work). */
typedef struct error_run {
    fsp_mask mask; /* the fit's mask; the thread puts each round's control points in it */
    const fsp_scan *scan;
    const fsp_params *params;
    pthread_mutex_t lock;
    pthread_cond_t cv;
    int posted;    /* rounds handed over (under lock) */
    int closed;    /* the fit has returned: no more rounds (under lock) */
    int failed;    /* a round could not be copied: out of memory */
    fsp_real cp[FSP_FIT_MAX_CORRECTIONS + 1][FSP_MASK_ROWS][FSP_MASK_COLS][FSP_MASK_DIM];
    fsp_real (*uw[FSP_FIT_MAX_CORRECTIONS + 1])[2];
    fsp_fit_errors round[FSP_FIT_MAX_CORRECTIONS + 1];
    refined_share share;
} error_run;

/* fsp_fit_desc.round_fn: copies round k's control points and parameters. */
static void round_post(void *user, int k, const fsp_mask *mask, const fsp_real (*uw)[2])
{
    error_run *e = user;
    size_t bytes = sizeof(fsp_real[2]) * (size_t)e->scan->rows * (size_t)e->scan->cols;
    fsp_real(*copy)[2] = k <= FSP_FIT_MAX_CORRECTIONS ? malloc(bytes) : NULL;
    if (copy) {
        memcpy(copy, uw, bytes);
        memcpy(e->cp[k], mask->cp, sizeof e->cp[k]);
        e->uw[k] = copy;
    }
    pthread_mutex_lock(&e->lock);
    if (copy && !e->failed && e->posted == k)
        e->posted = k + 1;
    else
        e->failed = 1;
    pthread_cond_broadcast(&e->cv);
    pthread_mutex_unlock(&e->lock);
}

/* No more rounds will come. */
static void round_close(error_run *e)
{
    pthread_mutex_lock(&e->lock);
    e->closed = 1;
    pthread_cond_broadcast(&e->cv);
    pthread_mutex_unlock(&e->lock);
}

static void *error_run_main(void *arg)
{
    error_run *e = arg;
    int k;
    for (k = 0;; k++) {
        fsp_params pa;
        /* The rounds are measured once the fit has returned: `ms` stays the fit's own
         * time, and the refinement after it is the longer work beside them. */
        pthread_mutex_lock(&e->lock);
        while (!e->closed)
            pthread_cond_wait(&e->cv, &e->lock);
        if (e->posted <= k) {
            pthread_mutex_unlock(&e->lock);
            break;
        }
        pthread_mutex_unlock(&e->lock);
        memcpy(e->mask.cp, e->cp[k], sizeof e->mask.cp);
        pa = *e->params;
        pa.uw = e->uw[k];
        pa.separable = 0;
        fsp_fit_errors_compute(&e->round[k], &e->mask, e->scan, &pa, 0);
        free(e->uw[k]);
        e->uw[k] = NULL;
    }
    share_work(&e->share);
    return NULL;
}

int cmd_fit(int argc, char **argv)
{
    static fsp_mask mask;
    fit_opts o;
    fsp_fit_desc desc;
    fsp_fit_report rep;
    fsp_fit_errors base_errors, refined = { 0, 0, 0, 0 };
    fsp_diag diag = { 0, 0, -1, "", "" };
    fsp_result r;
    size_t wsize;
    void *work;
    double t0, ms;
    error_run *er = NULL;
    pthread_t er_thread;
    int er_threaded = 0, failed, k;
    tool_out mo, tplo, *group[3];
    tool_progress prog;
    char texpath[4096] = "", texture[FSP_PATH_MAX] = "";
    int st = parse_fit_args(&o, argc, argv, 0);
    if (st >= 100)
        return st - 100;
    if (st)
        return usage_fit(stderr, 0);
    /* A mesh with a texture gives the mask its colours: they go beside it. */
    if (o.mesh && o.import.texture && !o.texture_out)
        o.texture_out = mesh_texture_name(o.out);
    if (o.texture_out) {
        const char *slash = strrchr(o.out, '/');
        int dirlen = slash ? (int)(slash - o.out + 1) : 0;
        snprintf(texpath, sizeof texpath, "%.*s%s", dirlen, o.out, o.texture_out);
    }
    {
        const char *outs[3], *ins[3];
        outs[0] = o.out;
        outs[1] = o.texture_out ? texpath : NULL;
        outs[2] = o.template_out;
        ins[0] = o.scan;
        ins[1] = o.landmarks;
        ins[2] = o.import.texture;
        if ((st = tool_check_files(outs, 3, ins, 3)) != 0)
            return st;
    }
    /* --texture names the image from here; the mask names it from its own folder. */
    if (o.texture && tool_texture_from(texture, sizeof texture, o.texture, NULL, o.out) != 0)
        return TOOL_EXIT_FAIL;
    /* A mesh: a stage bar through the import, the points and the fit. */
    tool_progress_begin(&prog, o.mesh ? TOOL_IMPORT_STAGES + 2 : 0, o.quiet || !o.mesh);
    o.import.progress = &prog;
    o.import.quiet = o.quiet;
    g_scan = o.mesh ? tool_import(o.scan, &o.import, &g_import) : tool_load_scan(o.scan);
    g_imported = o.mesh && g_scan;
    if (g_imported && g_import.texture_source == TOOL_TEXTURE_MATERIAL && !o.texture_out) {
        /* The OBJ's material coloured the scan: the colours go beside the mask, as with
         * --texture, under a name checked now that it is known. */
        const char *outs[3], *ins[2];
        const char *slash = strrchr(o.out, '/');
        o.texture_out = mesh_texture_name(o.out);
        snprintf(texpath, sizeof texpath, "%.*s%s", slash ? (int)(slash - o.out + 1) : 0, o.out,
                 o.texture_out);
        outs[0] = o.out;
        outs[1] = texpath;
        outs[2] = o.template_out;
        ins[0] = o.scan;
        ins[1] = g_import.texture;
        if ((st = tool_check_files(outs, 3, ins, 2)) != 0) {
            tool_progress_end(&prog);
            return st;
        }
    }
    tool_progress_step(&prog, TOOL_IMPORT_STAGES, "fit: points          ");
    if (!g_scan || make_params(&o) != 0) {
        tool_progress_end(&prog);
        return TOOL_EXIT_FAIL;
    }
    tool_time_mark("fit: points");
    tool_progress_step(&prog, TOOL_IMPORT_STAGES + 1, "fit: fitting         ");
    wsize = fsp_fit_workspace_size(g_scan);
    work = malloc(wsize);
    if (!work) {
        tool_progress_end(&prog);
        tool_error("out of memory");
        return TOOL_EXIT_FAIL;
    }
    fsp_mask_init(&mask);
    fsp_mask_default_trims(&mask);
    if (o.texture)
        snprintf(mask.texture, sizeof mask.texture, "%s", texture);
    memset(&desc, 0, sizeof desc);
    desc.path = o.path;
    desc.corrections = o.corrections;
    desc.smooth = o.smooth;
    desc.hold_radius = o.hold;
    if (!(er = calloc(1, sizeof *er))) {
        free(work);
        tool_progress_end(&prog);
        tool_error("out of memory");
        return TOOL_EXIT_FAIL;
    }
    er->mask = mask;
    er->scan = g_scan;
    er->params = g_params;
    pthread_mutex_init(&er->lock, NULL);
    pthread_cond_init(&er->cv, NULL);
    share_init(&er->share, g_scan, g_params);
    desc.round_fn = round_post;
    desc.round_user = er;
    /* one core or no thread: the rounds are measured after the refinement instead */
    er_threaded = pthread_create(&er_thread, NULL, error_run_main, er) == 0;
    /* Timed without the error figures, the workspace's pages mapped first: `ms` is the
     * fit alone (and the copies of its rounds for the error run). */
    memset(work, 0, wsize);
    desc.skip_errors = 1;
    t0 = tool_now();
    r = fsp_fit_grid(&mask, g_scan, g_params, &desc, work, wsize, &rep, &diag);
    ms = 1e3 * (tool_now() - t0);
    round_close(er);
    free(work);
    tool_time_mark("fit: fitted");
    tool_progress_step(&prog, TOOL_IMPORT_STAGES + 2, "fit: done            ");
    tool_progress_end(&prog);
    if (r == FSP_OK && o.smooth > 0 && rep.auto_refuses) {
        if (rep.points < FSP_MASK_CPS)
            tool_error("warning: %s: %d valid samples for the %d control points: --smooth %g shapes "
                       "the rest", o.scan, rep.points, FSP_MASK_CPS, o.smooth);
        else
            tool_error("warning: %s: %d of the %d control points are not decided by the data: "
                       "--smooth %g alone shapes them", o.scan, rep.undetermined, FSP_MASK_CPS, o.smooth);
    }
    /* The refinement starts from the given (pinned) parameters, not the corrected ones
     * (fsp_fit_desc.uw_out): where the base lies far from the skin, in the nasion's valley,
     * the corrected ones jump between the valley's sides and the overlays fold (measured
     * with refinebench --corrected: eyes 0.51 -> 0.76 of the unrefined error, 26 overlays
     * left folded on 21 heads). */
    /* An open mouth's hole follows its inner lips on the fitted surface, and an open eye's
     * its lids (a closed eye has none), before the refinement, which leaves the samples
     * inside the trims out of its rectangles. */
    if (r == FSP_OK) {
        fit_mouth_trim(&mask, mouth_points(&o), mouth_open(&o), &g_mouth);
        fit_eye_trims(&mask, mouth_points(&o), &g_eyes);
        tool_time_mark("fit: trims");
    }
    st = r == FSP_OK ? fit_refine_run(&o.refine, &mask, g_scan, g_params, o.scan) : -1;
    if (r == FSP_OK)
        tool_time_mark("fit: refined");
    /* The refined mask's figures (the report's, see below), with the error run's help
     * once the rounds are measured; `mask` is not written again until the join. */
    share_publish(&er->share, st == 0 && mask.noverlays > 0 ? &mask : NULL);
    share_work(&er->share);
    if (er_threaded)
        pthread_join(er_thread, NULL);
    else
        error_run_main(er);
    if (r == FSP_OK)
        tool_time_mark("fit: errors");
    failed = er->failed || er->posted != rep.corrections + 1;
    for (k = 0; r == FSP_OK && !failed && k <= rep.corrections; k++)
        rep.round[k] = er->round[k];
    rep.errors = rep.round[rep.corrections];
    base_errors = rep.errors;
    if (er->share.nchunks)
        share_combine(&refined, &er->share);
    for (k = 0; k <= FSP_FIT_MAX_CORRECTIONS; k++)
        free(er->uw[k]);
    pthread_mutex_destroy(&er->share.lock);
    pthread_cond_destroy(&er->share.ready_cv);
    pthread_mutex_destroy(&er->lock);
    pthread_cond_destroy(&er->cv);
    free(er);
    if (r != FSP_OK) {
        tool_report(o.scan, r, &diag);
        if (r == FSP_E_TOO_FEW_POINTS && o.smooth == FSP_FIT_SMOOTH_AUTO)
            tool_error("%s: nothing written; --smooth LAMBDA (auto's is %g) insists, the smoothness "
                       "term then shaping what the data do not decide", o.scan, FSP_FIT_SMOOTH_DEFAULT);
        return TOOL_EXIT_FAIL;
    }
    if (st != 0)
        return TOOL_EXIT_FAIL;
    if (failed) {
        tool_error("out of memory");
        return TOOL_EXIT_FAIL;
    }
    if (tool_check_mask_finite(&mask, o.out) || errors_finite(&rep, o.scan))
        return TOOL_EXIT_FAIL;
    /* The report's figures are the written mask's: with overlays, the refined surface's;
     * the base fit's go beside the overlays' lines. */
    if (mask.noverlays > 0) {
        rep.errors = refined;
        if (errors_finite(&rep, o.scan))
            return TOOL_EXIT_FAIL;
    }
    if (o.texture_out)
        snprintf(mask.texture, sizeof mask.texture, "%s", o.texture_out);
    /* The mask, its texture and the template are written in full to temporaries and
     * committed as one: a failed fit, write or rename of any leaves none behind. */
    if (tool_out_open(&mo, o.out) != 0)
        return TOOL_EXIT_FAIL;
    r = fsp_mask_write(&mask, tool_out_sink, &mo);
    if (r != FSP_OK) {
        tool_error("%s: write failed: %s", o.out, tool_out_error(&mo));
        tool_out_abort(&mo);
        return TOOL_EXIT_FAIL;
    }
    if (tool_out_close(&mo) != 0)
        return TOOL_EXIT_FAIL;
    if (o.template_out && tool_save_begin(&tplo, o.template_out, write_tpl, &g_template_out) != 0) {
        tool_out_abort(&mo);
        return TOOL_EXIT_FAIL;
    }
    if (o.texture_out) {
        /* The scan's colours, laid out as the fitted (s, t) address them, beside the mask. */
        fsp_image img;
        tool_membuf png = { NULL, 0, 0 };
        tool_out to;
        int rc;
        img.width = g_scan->cols;
        img.height = g_scan->rows;
        img.kind = FSP_PIXEL_U8;
        img.z = NULL;
        img.rgba = tool_scan_texture(g_scan);
        if (!img.rgba) {
            tool_error("out of memory");
            tool_out_abort(&mo);
            if (o.template_out)
                tool_out_abort(&tplo);
            return TOOL_EXIT_FAIL;
        }
        rc = render_encode(&png, &img, 6, texpath);
        free(img.rgba);
        if (rc == 0 && (rc = tool_out_open(&to, texpath)) == 0 &&
            (rc = tool_out_sink(&to, png.data, png.len)) != 0) {
            tool_error("%s: write failed: %s", texpath, tool_out_error(&to));
            tool_out_abort(&to);
        }
        tool_membuf_free(&png);
        group[0] = &to;
        group[1] = &mo;
        group[2] = &tplo;
        if (rc != 0 || tool_out_commit_all(group, o.template_out ? 3 : 2) != 0) {
            tool_out_abort(&mo);
            if (o.template_out)
                tool_out_abort(&tplo);
            return TOOL_EXIT_FAIL;
        }
    } else {
        group[0] = &mo;
        group[1] = &tplo;
        if (tool_out_commit_all(group, o.template_out ? 2 : 1) != 0)
            return TOOL_EXIT_FAIL;
    }
    if (g_points.have)
        locate_points(&g_points, &mask, g_scan);
    g_base_errors = &base_errors;
    print_report(&o, &rep, ms, 1);
    tool_time_mark("fit: written");
    return TOOL_EXIT_OK;
}

int cmd_eval(int argc, char **argv)
{
    static fsp_mask mask;
    fit_opts o;
    fsp_fit_report rep;
    int st = parse_fit_args(&o, argc, argv, 1);
    if (st >= 100)
        return st - 100;
    if (st)
        return usage_fit(stderr, 1);
    {
        const char *ins[3];
        ins[0] = o.mask;
        ins[1] = o.scan;
        ins[2] = o.landmarks;
        if ((st = tool_check_files(&o.heatmap, 1, ins, 3)) != 0)
            return st;
    }
    if (tool_load_mask(&mask, o.mask) != 0 || !(g_scan = tool_load_scan(o.scan)) ||
        make_params(&o) != 0)
        return TOOL_EXIT_FAIL;
    memset(&rep, 0, sizeof rep);
    rep.points = fsp_scan_count_valid(g_scan);
    fsp_fit_errors_compute(&rep.errors, &mask, g_scan, g_params, 0);
    if (o.heatmap && tool_heatmap_write(o.heatmap, &mask, o.mask, g_scan, o.scan, g_params,
                                        o.heatmap_max, o.quiet) != 0)
        return TOOL_EXIT_FAIL;
    print_report(&o, &rep, 0, 0);
    return TOOL_EXIT_OK;
}
