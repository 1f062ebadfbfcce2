/* tools/cmd_demo.c — facerender demo: the built-in demo. It synthesises the built-in face,
 * fits it (printing the fit report), then renders the paper's figures: the control net
 * (Fig. 1), the shaded scan beside the fitted mask (Fig. 6), neutral / friendly / angry /
 * sad side by side with the scan's colours texture-mapped and eyes and mouth cut out
 * (Fig. 7), one image per emotion prototype, and a 2-second animation through them; then
 * the shipped ICT head fitted, and refined, with a close-up of its mouth and eyes plain
 * beside refined. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "commands.h"
#include "files.h"
#include "fit_refine.h"
#include "import.h"
#include "render_job.h"
#include "template.h"
#include "image.h"
#include "tool.h"

/* The demo's pictures: 512 x 512 panels on a light background, 4x MSAA. */
#define DEMO_SIZE 512
#define DEMO_FPS 25

static int demo_save_texture(const fsp_scan *scan, const char *path)
{
    fsp_image img;
    int rc;
    img.width = scan->cols;
    img.height = scan->rows;
    img.kind = FSP_PIXEL_U8;
    img.z = NULL;
    img.rgba = tool_scan_texture(scan);
    if (!img.rgba) {
        tool_error("out of memory");
        return -1;
    }
    rc = render_write_image(path, &img, 6);
    free(img.rgba);
    return rc;
}

/* Copies a w x h RGBA8 panel into column x0 of a dst_w-wide image. */
static void paste(unsigned char *dst, int dst_w, const fsp_image *src, int x0)
{
    int y;
    for (y = 0; y < src->height; y++)
        memcpy(dst + 4 * ((size_t)y * (size_t)dst_w + (size_t)x0),
               (const unsigned char *)src->rgba + 4 * (size_t)y * (size_t)src->width,
               4 * (size_t)src->width);
}

/* Draws `panels` masks (or the scan, for a NULL mask) side by side into path. */
static int demo_strip(render_job *j, const fsp_mask *const *masks, int panels,
                      const fsp_scan *scan, const char *path)
{
    fsp_image strip, img;
    int k, rc = 0;
    strip.width = DEMO_SIZE * panels;
    strip.height = DEMO_SIZE;
    strip.kind = FSP_PIXEL_U8;
    strip.z = NULL;
    strip.rgba = malloc(fsp_image_bytes(strip.width, strip.height, FSP_PIXEL_U8));
    if (!strip.rgba) {
        tool_error("out of memory");
        return -1;
    }
    for (k = 0; k < panels && rc == 0; k++) {
        fsp_scan *keep = j->scan;
        if (!masks[k])
            j->scan = (fsp_scan *)(size_t)scan;
        rc = render_job_draw(j, masks[k] ? masks[k] : &j->base, masks[k] == NULL, &img, NULL);
        j->scan = keep;
        if (rc == 0) {
            paste(strip.rgba, strip.width, &img, DEMO_SIZE * k);
            free(img.rgba);
        }
    }
    if (rc == 0)
        rc = render_write_image(path, &strip, -1);
    free(strip.rgba);
    return rc;
}

static int write_text(const char *path, const char *text)
{
    tool_out o;
    if (tool_out_open(&o, path) != 0)
        return -1;
    fputs(text, o.f);
    return tool_out_commit(&o);
}

/* Renders the figures of the fitted `mask` into dir; progress on a terminal unless quiet. */
static int demo_render(const char *dir, const fsp_mask *mask, const fsp_scan *scan, int quiet)
{
    static fsp_mask posed[64];
    static render_job j;
    const fsp_mask *strip[2], *pstrip[64];
    const char *names[64];
    int nnames;
    render_opts o;
    render_seq *seq;
    tool_progress prog;
    unsigned char *tex;
    char path[4096], anim[4096], seqpath[4096];
    int k, rc = 0, nexpr = 4, nframes = 0, done = 0;
    double t0 = tool_now();

    tex = tool_scan_texture(scan);
    if (!tex) {
        tool_error("out of memory");
        return -1;
    }
    render_opts_init(&o);
    o.width = o.height = DEMO_SIZE;
    o.background[0] = 0.875f;
    o.background[1] = 0.89f;
    o.background[2] = 0.918f;
    o.background[3] = 1.0f;
    snprintf(path, sizeof path, "%s/net.png", dir);
    o.out = path;
    o.no_texture = 1;
    /* The paper's four, then every other expression of the AU table (the emotion
     * prototypes: happiness, sadness, anger, surprise, fear, disgust). */
    nnames = 0;
    for (k = 0; render_pose_emotions[k]; k++)
        names[nnames++] = render_pose_emotions[k];
    {
        const char *table[64];
        int n = render_pose_expressions(table, 64, NULL), a, b;
        if (n < 0) {
            free(tex);
            return -1;
        }
        for (a = 0; a < n && nnames < 64; a++) {
            for (b = 0; b < nnames && strcmp(names[b], table[a]) != 0; b++)
                ;
            if (b == nnames)
                names[nnames++] = table[a];
        }
    }
    if (render_job_init(&j, &o, mask, NULL)) {
        free(tex);
        return -1;
    }
    /* The stills: the net, the scan beside the mask, the expressions' strip and one
     * picture per expression; the animation's frames have animate's own bar. */
    tool_progress_begin(&prog, 3 + nnames, quiet);
    /* Fig. 1: the control net over the shaded mask. */
    j.o.net = 1;
    rc = render_job_still(&j);
    j.o.net = 0;
    tool_progress_step(&prog, ++done, "figures");
    /* Fig. 6: the scan as a shaded surface beside the fitted mask. */
    if (rc == 0) {
        strip[0] = NULL;
        strip[1] = mask;
        snprintf(path, sizeof path, "%s/scan_vs_mask.png", dir);
        rc = demo_strip(&j, strip, 2, scan, path);
        tool_progress_step(&prog, ++done, "figures");
    }
    /* Fig. 7: the expressions, textured, with holes. */
    if (rc == 0)
        rc = render_job_set_texture(&j, tex, scan->cols, scan->rows);
    for (k = 0; rc == 0 && k < nnames; k++) {
        render_pose_spec spec = { NULL, NULL, NULL };
        spec.expr = names[k];
        rc = render_pose_apply(&posed[k], mask, &spec);
        pstrip[k] = &posed[k];
    }
    if (rc == 0) {
        snprintf(path, sizeof path, "%s/expressions.png", dir);
        rc = demo_strip(&j, pstrip, nexpr, scan, path);
        tool_progress_step(&prog, ++done, "figures");
    }
    for (k = 0; rc == 0 && k < nnames; k++) {
        snprintf(path, sizeof path, "%s/%s.png", dir, names[k]);
        rc = demo_strip(&j, &pstrip[k], 1, scan, path);
        tool_progress_step(&prog, ++done, "figures");
    }
    tool_progress_end(&prog);
    /* The 2-second animation through the prototypes. */
    if (rc == 0) {
        snprintf(seqpath, sizeof seqpath, "%s/emotions.fsq", dir);
        rc = write_text(seqpath,
                        "facespline-seq 1\n"
                        "# neutral -> friendly -> angry -> sad -> neutral in two seconds\n"
                        "fps 25\n"
                        "key 0 neutral smooth\n"
                        "key 0.5 friendly smooth\n"
                        "key 1.0 angry smooth\n"
                        "key 1.5 sad smooth\n"
                        "key 2.0 neutral\n");
    }
    if (rc == 0) {
        snprintf(anim, sizeof anim, "%s/anim", dir);
        if (mkdir(anim, 0777) != 0 && errno != EEXIST) {
            tool_error("%s: %s", anim, strerror(errno));
            rc = -1;
        }
    }
    if (rc == 0) {
        seq = render_seq_open(seqpath, mask, NULL);
        rc = seq ? 0 : -1;
        if (seq) {
            snprintf(anim, sizeof anim, "%s/anim/frame_%%04d.png", dir);
            j.o.out = anim;
            j.o.quiet = quiet;
            nframes = render_seq_frames(seq);
            rc = render_job_animate(&j, seq, 0, nframes - 1);
            render_seq_close(seq);
        }
    }
    render_job_free(&j);
    free(tex);
    if (rc != 0)
        return -1;
    printf("\nrendered in %.1f s (%s):\n", tool_now() - t0, "OSMesa, 512 x 512, 4x MSAA");
    printf("  %s/net.png           the control net over the mask (Fig. 1)\n", dir);
    printf("  %s/scan_vs_mask.png  the scan, shaded, beside the fitted mask (Fig. 6)\n", dir);
    printf("  %s/expressions.png   neutral, friendly, angry, sad; textured, with holes (Fig. 7)\n",
           dir);
    printf("  %s/NAME.png          one image per expression:", dir);
    for (k = 0; k < nnames; k++)
        printf(" %s", names[k]);
    printf("\n");
    printf("  %s/anim/frame_0000.png .. frame_%04d.png  2 s at %d fps (%s)\n", dir, nframes - 1,
           DEMO_FPS, "emotions.fsq");
    return 0;
}

/* Fits `scan` with `params` (and `corrections` rounds) into mask; puts its report row, a
 * line, into row (printed by the caller, after any progress bar has ended). */
static int demo_fit(fsp_mask *mask, const fsp_scan *scan, const fsp_params *params,
                    int corrections, const char *label, char *row, size_t cap)
{
    fsp_fit_desc desc;
    fsp_fit_report rep;
    fsp_diag diag = { 0, 0, -1, "", "" };
    size_t wsize = fsp_fit_workspace_size(scan);
    void *work = malloc(wsize);
    fsp_result r;
    double t0, ms;
    if (!work) {
        tool_error("out of memory");
        return -1;
    }
    memset(&desc, 0, sizeof desc);
    desc.corrections = corrections;
    desc.skip_errors = 1;
    /* ms is the fit alone, warm: a first run maps the workspace and fills the caches. */
    r = fsp_fit_grid(mask, scan, params, &desc, work, wsize, &rep, &diag);
    t0 = tool_now();
    if (r == FSP_OK)
        r = fsp_fit_grid(mask, scan, params, &desc, work, wsize, &rep, &diag);
    ms = 1e3 * (tool_now() - t0);
    desc.skip_errors = 0;
    if (r == FSP_OK)
        r = fsp_fit_grid(mask, scan, params, &desc, work, wsize, &rep, &diag);
    free(work);
    if (r != FSP_OK) {
        tool_report("synthetic face", r, &diag);
        return -1;
    }
    snprintf(row, cap, "  %-24s %-9s %8.3f %8.3f %12.3f %12.3f %8.2f\n", label,
           rep.path == FSP_FIT_SEPARABLE ? "separable" : "general", 1e3 * rep.errors.rms,
           1e3 * rep.errors.max, 1e3 * rep.errors.rms_closest, 1e3 * rep.errors.max_closest, ms);
    return 0;
}

/* demo_fit, its row printed at once (no progress bar is drawn while the fits run). */
static int demo_fit_row(fsp_mask *mask, const fsp_scan *scan, const fsp_params *params,
                        int corrections, const char *label)
{
    char row[256];
    if (demo_fit(mask, scan, params, corrections, label, row, sizeof row) != 0)
        return -1;
    fputs(row, stdout);
    return 0;
}

/* The close-up of mouth and eyes: plain[k] beside refined[k], the camera aimed at the
 * middle of the four characteristic points of the plain mask and closed in to them. */
/* The ICT pictures' settings: DEMO_SIZE square, the page's grey-blue background, the
 * surface untextured (the shipped ICT head has no colour). */
static void demo_ict_opts(render_opts *o)
{
    render_opts_init(o);
    o->width = o->height = DEMO_SIZE;
    o->background[0] = 0.875f;
    o->background[1] = 0.89f;
    o->background[2] = 0.918f;
    o->background[3] = 1.0f;
    o->no_texture = 1;
}

static int demo_closeup(const fsp_mask *plain, const fsp_mask *refined, const char *path)
{
    static render_job j;
    render_opts o;
    const fsp_mask *strip[2];
    fsp_real p[FSP_FEATURE_COUNT][3], span = 0;
    int f, c, rc;
    demo_ict_opts(&o);
    o.out = path;
    if (render_job_init(&j, &o, plain, NULL))
        return -1;
    fsp_mask_feature_points(plain, p);
    for (c = 0; c < 3; c++) {
        j.camera.target[c] = 0;
        for (f = 0; f < FSP_FEATURE_COUNT; f++)
            j.camera.target[c] += p[f][c] / FSP_FEATURE_COUNT;
    }
    /* eyes and mouth corners fill the frame with a margin: the radius is the farthest
     * point's distance from the middle, and a third more */
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        fsp_real d = 0;
        for (c = 0; c < 3; c++)
            d += (p[f][c] - j.camera.target[c]) * (p[f][c] - j.camera.target[c]);
        span = sqrt(d) > span ? sqrt(d) : span;
    }
    j.camera.radius = 1.35 * span;
    strip[0] = plain;
    strip[1] = refined;
    rc = demo_strip(&j, strip, 2, NULL, path);
    render_job_free(&j);
    return rc;
}

/* The ICT-FaceKit head shipped in data/, found from the working directory. */
#define DEMO_ICT "data/ict/generic_neutral_mesh.obj.gz"

/* The no-hand-work path on the shipped head: import it (head frame, face window from the
 * points found on a coarse grid), find the points on the face grid, fit pinned, pose and
 * render it; a build or checkout without what it needs skips it, saying why. */
static int demo_ict(const char *dir, int quiet)
{
    static fsp_mask mask, posed[2], refined, closeup[2];
    fit_refine_opts ro;
    static render_job j;
    tool_import_opts io;
    fsp_scan *scan;
    fsp_params *params = NULL;
    fsp_landmarks lm;
    render_opts o;
    const fsp_mask *strip[3];
    tool_progress prog;
    char path[4096], row[256] = "";
    FILE *f = fopen(DEMO_ICT, "rb");
    int k, rc = -1;
    printf("\nno hand work: %s (ICT-FaceKit, MIT) imported, its points found, fitted as fit MESH does\n",
           DEMO_ICT);
    if (!f) {
        printf("  skipped: no %s in this directory\n", DEMO_ICT);
        return 0;
    }
    fclose(f);
    /* Four steps, the import the longest (the head scanner's turns and windows). */
    tool_progress_begin(&prog, 5, quiet);
    tool_progress_step(&prog, 0, "ict head");
    memset(&io, 0, sizeof io);
    io.no_material = 1; /* shown untextured: its MTL is not shipped */
    scan = tool_import(DEMO_ICT, &io, NULL);
    tool_progress_step(&prog, 1, "ict head");
    if (!scan || tool_detect_landmarks(&lm, scan, DEMO_ICT, NULL) != 0) {
        tool_progress_end(&prog);
        printf("  skipped: see the message above\n");
        free(scan);
        return 0;
    }
    /* fit MESH's default parameters: registered to the built-in template, else pinned */
    if (!(params = tool_params_new(scan->rows, scan->cols)) ||
        (tool_param_registered(params, scan, &lm, NULL, NULL, NULL, DEMO_ICT, row, sizeof row) != 0 &&
         fsp_param_pinned(params, scan, &lm, NULL) != FSP_OK)) {
        tool_progress_end(&prog);
        tool_error("demo: the points found on %s do not pin", DEMO_ICT);
        goto done;
    }
    row[0] = 0;
    tool_progress_step(&prog, 2, "ict head");
    fsp_mask_init(&mask);
    fsp_mask_default_trims(&mask);
    /* As fit MESH does: three rounds of correction. The model is in centimetres: the
     * report's figures are printed in mm like the synthetic face's. */
    for (k = 0; k < scan->rows * scan->cols; k++)
        if (scan->valid[k]) {
            scan->xyz[k][0] *= 0.01;
            scan->xyz[k][1] *= 0.01;
            scan->xyz[k][2] *= 0.01;
        }
    rc = demo_fit(&mask, scan, params, 3,
                  params->kind == FSP_PARAM_REGISTERED ? "ICT head, registered + 3" : "ICT head, pinned + 3", row,
                  sizeof row);
    if (rc != 0)
        goto done;
    tool_progress_step(&prog, 3, "ict head");
    rc = -1;
    snprintf(path, sizeof path, "%s/ict_head.fsm", dir);
    if (tool_save_mask(&mask, path) != 0)
        goto done;
    /* and refined as fit MESH does by default: mouth and eyes, two levels */
    refined = mask;
    memset(&ro, 0, sizeof ro);
    if (fit_refine_defaults(&ro, 1) != 0 || fit_refine_run(&ro, &refined, scan, params, DEMO_ICT) != 0)
        goto done;
    snprintf(path, sizeof path, "%s/ict_refined.fsm", dir);
    if (tool_save_mask(&refined, path) != 0)
        goto done;
    for (k = 0; k < 2; k++) {
        render_pose_spec spec = { NULL, NULL, NULL };
        spec.expr = "friendly";
        if (render_pose_apply(&closeup[k], k ? &refined : &mask, &spec) != 0)
            goto done;
    }
    snprintf(path, sizeof path, "%s/ict_refine.png", dir);
    if (demo_closeup(&closeup[0], &closeup[1], path) != 0)
        goto done;
    tool_progress_step(&prog, 4, "ict head");
    for (k = 0; k < 2; k++) {
        render_pose_spec spec = { NULL, NULL, NULL };
        spec.expr = k ? "friendly" : "neutral";
        if (render_pose_apply(&posed[k], &mask, &spec) != 0)
            goto done;
    }
    demo_ict_opts(&o);
    snprintf(path, sizeof path, "%s/ict_head.png", dir);
    o.out = path;
    if (render_job_init(&j, &o, &mask, NULL))
        goto done;
    strip[0] = NULL;
    strip[1] = &posed[0];
    strip[2] = &posed[1];
    rc = demo_strip(&j, strip, 3, scan, path);
    render_job_free(&j);
    if (rc == 0)
        tool_progress_step(&prog, 5, "ict head");
done:
    tool_progress_end(&prog);
    fputs(row, stdout);
    if (rc == 0) {
        printf("  refined: mouth and eyes, %d levels, %d overlay control points\n", ro.levels,
               fsp_refine_cp_count(&refined));
        printf("  %s/ict_head.fsm, %s/ict_head.png (the scan, the mask neutral and friendly)\n",
               dir, dir);
        printf("  %s/ict_refined.fsm, %s/ict_refine.png (mouth and eyes, friendly: plain, refined)\n",
               dir, dir);
    }
    free(params);
    free(scan);
    return rc;
}

#define DEMO_USAGE                                                                         \
    "usage: facerender demo [-o DIR] [--quiet]\n\n"                                          \
    "  -o DIR      where the figures go (default: demo)\n"                                   \
    "  --quiet     no progress bars (drawn on stderr when it is a terminal)\n"

int cmd_demo(int argc, char **argv)
{
    /* Heap grid and parameters, reachable until exit (the demo's paths all end the run). */
    static fsp_scan *scan;
    static fsp_params *params;
    static fsp_mask mask;
    fsp_landmarks lm;
    fsp_synth_desc sd = { 0, 0, 0, 0, 0 };
    const char *dir = "demo";
    char path[4096];
    int i, quiet = 0;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-o") && i + 1 < argc) {
            dir = argv[++i];
        } else if (!strcmp(argv[i], "--quiet") || !strcmp(argv[i], "-q")) {
            quiet = 1;
        } else if (!strcmp(argv[i], "--help")) {
            printf("%s", DEMO_USAGE);
            return TOOL_EXIT_OK;
        } else {
            tool_error("demo: unknown argument '%s'", argv[i]);
            fputs(DEMO_USAGE, stderr);
            return TOOL_EXIT_USAGE;
        }
    }
    if (mkdir(dir, 0777) != 0 && errno != EEXIST) {
        tool_error("%s: %s", dir, strerror(errno));
        return TOOL_EXIT_FAIL;
    }
    {   /* what it writes, checked before any work as every command's outputs are: a
         * folder that is a file or cannot be written, an output that is a folder */
        static const char *const names[] = { "face.fsg", "face.fsl", "face.fsm", "face_texture.png",
                                             "net.png", "scan_vs_mask.png", "expressions.png",
                                             "emotions.fsq", "ict_head.fsm", "ict_head.png",
                                             "ict_refined.fsm", "ict_refine.png" };
        static char outs[sizeof names / sizeof names[0]][4096];
        const char *o[sizeof names / sizeof names[0]];
        size_t n;
        int st;
        for (n = 0; n < sizeof names / sizeof names[0]; n++) {
            snprintf(outs[n], sizeof outs[n], "%s/%s", dir, names[n]);
            o[n] = outs[n];
        }
        if ((st = tool_check_files(o, (int)n, NULL, 0)) != 0)
            return st;
    }
    if (!(scan = tool_scan_new(200, 200)) || !(params = tool_params_new(200, 200)))
        return TOOL_EXIT_FAIL;
    fsp_synth_face(scan, &lm, &sd);
    printf("facespline demo: the built-in synthetic face, %d x %d samples, fitted with the\n"
           "13 x 16 bicubic mask (errors in mm; ms is the fit alone)\n\n", scan->rows, scan->cols);
    printf("  %-24s %-9s %8s %8s %12s %12s %8s\n", "parameters", "path", "rms", "max",
           "rms_closest", "max_closest", "ms");
    fsp_mask_init(&mask);
    fsp_mask_default_trims(&mask);
    fsp_param_equidistant(params, scan);
    if (demo_fit_row(&mask, scan, params, 0, "equidistant") != 0)
        return TOOL_EXIT_FAIL;
    fsp_param_chord(params, scan);
    if (demo_fit_row(&mask, scan, params, 0, "chord") != 0)
        return TOOL_EXIT_FAIL;
    fsp_param_equidistant(params, scan);
    if (demo_fit_row(&mask, scan, params, 2, "equidistant + 2 corr.") != 0)
        return TOOL_EXIT_FAIL;
    if (fsp_param_pinned(params, scan, &lm, NULL) != FSP_OK) {
        tool_error("demo: the synthetic landmarks do not pin");
        return TOOL_EXIT_FAIL;
    }
    if (demo_fit_row(&mask, scan, params, 0, "pinned") != 0)
        return TOOL_EXIT_FAIL;
    if (demo_fit_row(&mask, scan, params, 3, "pinned + 3 corr.") != 0)
        return TOOL_EXIT_FAIL;
    /* what `facerender fit --landmarks` does by default: the mask the demo keeps */
    if (tool_param_registered(params, scan, &lm, NULL, NULL, NULL, "demo: the synthetic face", NULL, 0) != 0 ||
        demo_fit_row(&mask, scan, params, 3, "registered + 3 corr.") != 0)
        return TOOL_EXIT_FAIL;
    snprintf(path, sizeof path, "%s/face.fsg", dir);
    if (tool_save_scan(scan, path) != 0)
        return TOOL_EXIT_FAIL;
    snprintf(path, sizeof path, "%s/face.fsl", dir);
    if (tool_save_landmarks(&lm, path) != 0)
        return TOOL_EXIT_FAIL;
    /* The scan's colours beside the mask, named by it, so `facerender render face.fsm`
     * is textured like the demo's expressions. */
    snprintf(path, sizeof path, "%s/face_texture.png", dir);
    if (demo_save_texture(scan, path) != 0)
        return TOOL_EXIT_FAIL;
    snprintf(mask.texture, sizeof mask.texture, "face_texture.png");
    snprintf(path, sizeof path, "%s/face.fsm", dir);
    if (tool_save_mask(&mask, path) != 0)
        return TOOL_EXIT_FAIL;
    printf("\nwrote %s/face.fsg (scan), %s/face.fsl (landmarks), %s/face.fsm (registered mask, 3 corrections)\n",
           dir, dir, dir);
    if (demo_render(dir, &mask, scan, quiet) != 0)
        return TOOL_EXIT_FAIL;
    if (demo_ict(dir, quiet) != 0)
        return TOOL_EXIT_FAIL;
    return TOOL_EXIT_OK;
}
