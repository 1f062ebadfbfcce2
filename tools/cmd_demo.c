/* tools/cmd_demo.c — facerender demo: the built-in demo. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "commands.h"
#include "files.h"
#include "tool.h"

/* Fits `scan` with `params` (and `corrections` rounds) into mask; prints one report row. */
static int demo_fit(fsp_mask *mask, const fsp_scan *scan, const fsp_params *params,
                    int corrections, const char *label)
{
    fsp_fit_desc desc;
    fsp_fit_report rep;
    fsp_diag diag = { 0, 0, "", "" };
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
    t0 = tool_now();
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
    printf("  %-24s %-9s %8.3f %8.3f %12.3f %12.3f %8.2f\n", label,
           rep.path == FSP_FIT_SEPARABLE ? "separable" : "general", 1e3 * rep.errors.rms,
           1e3 * rep.errors.max, 1e3 * rep.errors.rms_closest, 1e3 * rep.errors.max_closest, ms);
    return 0;
}

int cmd_demo(int argc, char **argv)
{
    static fsp_scan scan;
    static fsp_params params;
    static fsp_mask mask;
    fsp_landmarks lm;
    fsp_synth_desc sd = { 0, 0, 0, 0, 0 };
    const char *dir = "demo";
    char path[4096];
    int i;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-o") && i + 1 < argc) {
            dir = argv[++i];
        } else if (!strcmp(argv[i], "--help")) {
            printf("usage: facerender demo [-o DIR]\n");
            return TOOL_EXIT_OK;
        } else {
            tool_error("demo: unknown argument '%s'", argv[i]);
            fprintf(stderr, "usage: facerender demo [-o DIR]\n");
            return TOOL_EXIT_USAGE;
        }
    }
    if (mkdir(dir, 0777) != 0 && errno != EEXIST) {
        tool_error("%s: %s", dir, strerror(errno));
        return TOOL_EXIT_FAIL;
    }
    fsp_synth_face(&scan, &lm, &sd);
    printf("facespline demo: the built-in synthetic face, %d x %d samples, fitted with the\n"
           "13 x 16 bicubic mask (errors in mm; ms is the fit alone)\n\n", scan.rows, scan.cols);
    printf("  %-24s %-9s %8s %8s %12s %12s %8s\n", "parameters", "path", "rms", "max",
           "rms_closest", "max_closest", "ms");
    fsp_mask_init(&mask);
    fsp_mask_default_trims(&mask);
    fsp_param_equidistant(&params, &scan);
    if (demo_fit(&mask, &scan, &params, 0, "equidistant") != 0)
        return TOOL_EXIT_FAIL;
    fsp_param_chord(&params, &scan);
    if (demo_fit(&mask, &scan, &params, 0, "chord") != 0)
        return TOOL_EXIT_FAIL;
    fsp_param_equidistant(&params, &scan);
    if (demo_fit(&mask, &scan, &params, 2, "equidistant + 2 corr.") != 0)
        return TOOL_EXIT_FAIL;
    if (fsp_param_pinned(&params, &scan, &lm, NULL) != FSP_OK) {
        tool_error("demo: the synthetic landmarks do not pin");
        return TOOL_EXIT_FAIL;
    }
    if (demo_fit(&mask, &scan, &params, 0, "pinned") != 0)
        return TOOL_EXIT_FAIL;
    snprintf(path, sizeof path, "%s/face.fsg", dir);
    if (tool_save_scan(&scan, path) != 0)
        return TOOL_EXIT_FAIL;
    snprintf(path, sizeof path, "%s/face.fsl", dir);
    if (tool_save_landmarks(&lm, path) != 0)
        return TOOL_EXIT_FAIL;
    snprintf(path, sizeof path, "%s/face.fsm", dir);
    if (tool_save_mask(&mask, path) != 0)
        return TOOL_EXIT_FAIL;
    printf("\nwrote %s/face.fsg (scan), %s/face.fsl (landmarks), %s/face.fsm (pinned mask)\n",
           dir, dir, dir);
    return TOOL_EXIT_OK;
}
