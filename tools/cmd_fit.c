/* tools/cmd_fit.c — facerender synth, fit, eval: the scan-to-mask part of the CLI. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "files.h"
#include "image.h"
#include "render_job.h"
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

int cmd_synth(int argc, char **argv)
{
    static fsp_scan scan;
    fsp_synth_desc d = { 0, 0, 0, 0, 0 };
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
        if (tool_check_files(outs, 2, NULL, 0) != 0)
            return TOOL_EXIT_USAGE;
    }
    if (fsp_synth_face(&scan, &lm, &d) != FSP_OK) {
        tool_error("synth: bad parameters");
        return TOOL_EXIT_USAGE;
    }
    if (tool_save_scan(&scan, out) != 0)
        return TOOL_EXIT_FAIL;
    if (lmout && tool_save_landmarks(&lm, lmout) != 0)
        return TOOL_EXIT_FAIL;
    return TOOL_EXIT_OK;
}

/* ---- fit and eval ---- */

typedef struct fit_opts {
    const char *scan, *mask, *out, *landmarks, *texture, *texture_out;
    fsp_param_kind param;
    int param_given, corrections, json;
    fsp_fit_path path;
} fit_opts;

static void print_errors_json(const fsp_fit_errors *e)
{
    printf("\"rms\": %.9g, \"max\": %.9g, \"rms_closest\": %.9g, \"max_closest\": %.9g", e->rms,
           e->max, e->rms_closest, e->max_closest);
}

static void print_report(const fit_opts *o, const fsp_fit_report *rep, double ms, int fit)
{
    int k;
    const char *path = rep->path == FSP_FIT_SEPARABLE ? "separable" : "general";
    if (o->json) {
        printf("{\"points\": %d, \"param\": \"%s\", ", rep->points, fsp_param_kind_name(o->param));
        if (fit)
            printf("\"path\": \"%s\", ", path);
        print_errors_json(&rep->errors);
        printf(", \"corrections\": %d", rep->corrections);
        if (fit) {
            printf(", \"rounds\": [");
            for (k = 0; k <= rep->corrections; k++) {
                printf("%s{", k ? ", " : "");
                print_errors_json(&rep->round[k]);
                printf("}");
            }
            printf("], \"ms\": %.4f", ms);
        }
        printf("}\n");
        return;
    }
    printf("points       %d\nparam        %s\n", rep->points, fsp_param_kind_name(o->param));
    if (fit)
        printf("path         %s\n", path);
    printf("rms          %.6g\nmax          %.6g\nrms_closest  %.6g\nmax_closest  %.6g\n",
           rep->errors.rms, rep->errors.max, rep->errors.rms_closest, rep->errors.max_closest);
    if (fit) {
        printf("corrections  %d\n", rep->corrections);
        for (k = 0; k <= rep->corrections && rep->corrections > 0; k++)
            printf("  round %d    rms %.6g  rms_closest %.6g  max_closest %.6g\n", k,
                   rep->round[k].rms, rep->round[k].rms_closest, rep->round[k].max_closest);
        printf("ms           %.3f   (assembling and solving, corrections included)\n", ms);
    }
}

static int usage_fit(FILE *f, int eval)
{
    if (eval)
        fprintf(f, "usage: facerender eval MASK.fsm SCAN.fsg [--param equidistant|chord|pinned]\n"
                   "                       [--landmarks FILE.fsl] [--json]\n");
    else
        fprintf(f, "usage: facerender fit SCAN.fsg -o MASK.fsm [--param equidistant|chord|pinned]\n"
                   "                      [--landmarks FILE.fsl] [--correct N] [--path auto|separable|general]\n"
                   "                      [--texture IMAGE | --texture-out IMAGE.png] [--json]\n");
    return f == stdout ? TOOL_EXIT_OK : TOOL_EXIT_USAGE;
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
        if (!strcmp(a, "--json")) {
            o->json = 1;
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
                strlen(o->texture_out) < 5 || strcmp(o->texture_out + strlen(o->texture_out) - 4, ".png")) {
                tool_error("--texture-out: '%s' must be a relative .png path (it is written beside the mask)",
                           o->texture_out);
                return TOOL_EXIT_USAGE;
            }
        } else if (!strcmp(a, "--param")) {
            if (!(v = value(argc, argv, &i)))
                return TOOL_EXIT_USAGE;
            if (fsp_param_kind_parse(v, &o->param) != FSP_OK) {
                tool_error("--param: '%s' is not one of equidistant, chord, pinned", v);
                return TOOL_EXIT_USAGE;
            }
            o->param_given = 1;
        } else if (!strcmp(a, "--correct") && !eval) {
            if (!(v = value(argc, argv, &i)))
                return TOOL_EXIT_USAGE;
            if (tool_parse_int(v, 0, FSP_FIT_MAX_CORRECTIONS, &n) != 0) {
                tool_error("--correct: '%s' is not an integer in 0..%d", v, FSP_FIT_MAX_CORRECTIONS);
                return TOOL_EXIT_USAGE;
            }
            o->corrections = (int)n;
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
    if (!o->scan || (eval && !o->mask) || (!eval && !o->out)) {
        tool_error(eval ? "eval: MASK.fsm and SCAN.fsg are required"
                        : "fit: SCAN.fsg and -o MASK.fsm are required");
        return TOOL_EXIT_USAGE;
    }
    if (!o->param_given)
        o->param = o->landmarks ? FSP_PARAM_PINNED : FSP_PARAM_EQUIDISTANT;
    if (o->texture && o->texture_out) {
        tool_error("fit: --texture and --texture-out exclude each other");
        return TOOL_EXIT_USAGE;
    }
    if (o->param == FSP_PARAM_PINNED && !o->landmarks) {
        tool_error("--param pinned needs --landmarks FILE.fsl");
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

static fsp_scan g_scan;
static fsp_params g_params;

/* Parameters for the loaded scan as the options say; 0 on success. */
static int make_params(const fit_opts *o)
{
    fsp_diag diag = { 0, 0, "", "" };
    fsp_result r;
    fsp_landmarks lm;
    if (o->param == FSP_PARAM_PINNED) {
        if (tool_load_landmarks(&lm, o->landmarks) != 0)
            return -1;
        r = fsp_param_pinned(&g_params, &g_scan, &lm, &diag);
        if (r != FSP_OK) {
            tool_report(o->landmarks, r, &diag);
            return -1;
        }
        return 0;
    }
    r = o->param == FSP_PARAM_CHORD ? fsp_param_chord(&g_params, &g_scan)
                                    : fsp_param_equidistant(&g_params, &g_scan);
    if (r != FSP_OK) {
        tool_error("%s: %s parameters: %s", o->scan, fsp_param_kind_name(o->param),
                   fsp_result_string(r));
        return -1;
    }
    return 0;
}

int cmd_fit(int argc, char **argv)
{
    static fsp_mask mask;
    fit_opts o;
    fsp_fit_desc desc;
    fsp_fit_report rep;
    fsp_diag diag = { 0, 0, "", "" };
    fsp_result r;
    size_t wsize;
    void *work;
    double t0, ms;
    tool_out mo;
    char texpath[4096] = "";
    int st = parse_fit_args(&o, argc, argv, 0);
    if (st >= 100)
        return st - 100;
    if (st)
        return usage_fit(stderr, 0);
    if (o.texture_out) {
        const char *slash = strrchr(o.out, '/');
        int dirlen = slash ? (int)(slash - o.out + 1) : 0;
        snprintf(texpath, sizeof texpath, "%.*s%s", dirlen, o.out, o.texture_out);
    }
    {
        const char *outs[2], *ins[2];
        outs[0] = o.out;
        outs[1] = o.texture_out ? texpath : NULL;
        ins[0] = o.scan;
        ins[1] = o.landmarks;
        if (tool_check_files(outs, 2, ins, 2) != 0)
            return TOOL_EXIT_USAGE;
    }
    if (tool_load_scan(&g_scan, o.scan) != 0 || make_params(&o) != 0)
        return TOOL_EXIT_FAIL;
    wsize = fsp_fit_workspace_size(&g_scan);
    work = malloc(wsize);
    if (!work) {
        tool_error("out of memory");
        return TOOL_EXIT_FAIL;
    }
    fsp_mask_init(&mask);
    fsp_mask_default_trims(&mask);
    if (o.texture)
        snprintf(mask.texture, sizeof mask.texture, "%s", o.texture);
    memset(&desc, 0, sizeof desc);
    desc.path = o.path;
    desc.corrections = o.corrections;
    /* Timed without the error figures, after a first run has mapped the workspace and
     * filled the caches: `ms` is the fit alone. */
    desc.skip_errors = 1;
    r = fsp_fit_grid(&mask, &g_scan, &g_params, &desc, work, wsize, &rep, &diag);
    t0 = tool_now();
    if (r == FSP_OK)
        r = fsp_fit_grid(&mask, &g_scan, &g_params, &desc, work, wsize, &rep, &diag);
    ms = 1e3 * (tool_now() - t0);
    if (r == FSP_OK) {
        desc.skip_errors = 0;
        r = fsp_fit_grid(&mask, &g_scan, &g_params, &desc, work, wsize, &rep, &diag);
    }
    free(work);
    if (r != FSP_OK) {
        tool_report(o.scan, r, &diag);
        return TOOL_EXIT_FAIL;
    }
    if (tool_check_mask_finite(&mask, o.out) || errors_finite(&rep, o.scan))
        return TOOL_EXIT_FAIL;
    if (o.texture_out)
        snprintf(mask.texture, sizeof mask.texture, "%s", o.texture_out);
    /* The mask is written in full first; the texture is committed only once it has been,
     * and the mask renamed into place last, so a failed write leaves neither behind. */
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
    if (o.texture_out) {
        /* The scan's colours, laid out as the fitted (s, t) address them, beside the mask. */
        fsp_image img;
        int rc;
        img.width = g_scan.cols;
        img.height = g_scan.rows;
        img.kind = FSP_PIXEL_U8;
        img.z = NULL;
        img.rgba = tool_scan_texture(&g_scan);
        if (!img.rgba) {
            tool_error("out of memory");
            tool_out_abort(&mo);
            return TOOL_EXIT_FAIL;
        }
        rc = render_write_image(texpath, &img, 6);
        free(img.rgba);
        if (rc != 0) {
            tool_out_abort(&mo);
            return TOOL_EXIT_FAIL;
        }
    }
    if (tool_out_commit(&mo) != 0)
        return TOOL_EXIT_FAIL;
    print_report(&o, &rep, ms, 1);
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
    if (tool_load_mask(&mask, o.mask) != 0 || tool_load_scan(&g_scan, o.scan) != 0 ||
        make_params(&o) != 0)
        return TOOL_EXIT_FAIL;
    memset(&rep, 0, sizeof rep);
    rep.points = fsp_scan_count_valid(&g_scan);
    fsp_fit_errors_compute(&rep.errors, &mask, &g_scan, &g_params, 0);
    print_report(&o, &rep, 0, 0);
    return TOOL_EXIT_OK;
}
