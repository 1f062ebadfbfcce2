/* tools/cmd_landmarks.c — facerender landmarks: the automatic characteristic points of a
 * range grid, as a landmarks file or JSON. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "detect.h"
#include "files.h"
#include "tool.h"

static int usage(FILE *f)
{
    fprintf(f, "usage: facerender landmarks SCAN.fsg [-o FILE.fsl] [--json] [--detector dlib|geometric|auto]\n"
               "                           [--overlay FILE.png] [--no-color] [--unit METRES]\n"
               "                           [--refine-points none|eyes|mouth|nose|all]\n"
               "  %s\n"
               "  --overlay: the view dlib saw, with its 68 points drawn (dlib only)\n"
               "  --unit: the geometric detector's metres per scan unit (default: none needed, its lengths\n"
               "    come from the head's own size)\n",
            tool_detector_help());
    return f == stdout ? TOOL_EXIT_OK : TOOL_EXIT_USAGE;
}

static void print_point(const char *name, double row, double col, const double xyz[3], double conf, int last)
{
    printf("  \"%s\": {\"row\": %.6g, \"col\": %.6g, \"xyz\": [%.9g, %.9g, %.9g], \"confidence\": %.3g}%s\n", name,
           row, col, xyz[0], xyz[1], xyz[2], conf, last ? "" : ",");
}

/* "NAME": "TEXT", with TEXT escaped for JSON. */
static void print_string_field(const char *name, const char *text)
{
    const unsigned char *p;
    printf("  \"%s\": \"", name);
    for (p = (const unsigned char *)text; *p; p++) {
        if (*p == '"' || *p == '\\')
            printf("\\%c", *p);
        else if (*p < 0x20)
            printf("\\u%04x", *p);
        else
            putchar(*p);
    }
    printf("\",\n");
}

/* The JSON fields of a detection after the five points: detector, note, points68. */
static void print_json(const tool_detection *d)
{
    const fsp_landmarks_found *found = &d->found;
    int f, k;
    printf("{\n  \"detector\": \"%s\",\n", tool_detector_name(d->used));
    if (d->note[0])
        print_string_field("note", d->note);
    for (f = 0; f < FSP_FEATURE_COUNT; f++)
        print_point(fsp_feature_name((fsp_feature)f), found->lm.row[f], found->lm.col[f], found->xyz[f],
                    found->confidence[f], 0);
    print_point("nose_tip", found->nose_row, found->nose_col, found->xyz[FSP_FEATURE_NOSE_TIP],
                found->confidence[FSP_FEATURE_NOSE_TIP], !d->has68);
    if (d->has68) {
        printf("  \"score\": %.3g,\n  \"views\": %d,\n  \"view\": {\"yaw\": %.2f, \"pitch\": %.2f},\n", d->score,
               d->views, d->yaw, d->pitch);
        printf("  \"points68\": [\n");
        for (k = 0; k < 68; k++)
            printf("    [%.6g, %.6g, %.9g, %.9g, %.9g]%s\n", d->p68[k][0], d->p68[k][1], d->p68[k][2], d->p68[k][3],
                   d->p68[k][4], k < 67 ? "," : "");
        printf("  ],\n  \"confidence68\": [");
        for (k = 0; k < 68; k++)
            printf("%.3g%s", d->conf68[k], k < 67 ? ", " : "");
        printf("]\n");
    }
    printf("}\n");
}

int cmd_landmarks(int argc, char **argv)
{
    fsp_scan *scan;
    tool_detection det;
    tool_detect_opts *opt = &tool_detect_options;
    const char *in = NULL, *out = NULL;
    int i, json = 0, f, k;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help"))
            return usage(stdout);
        if ((k = tool_detect_option(argc, argv, &i)) != 0) {
            if (k < 0)
                return TOOL_EXIT_USAGE;
        } else if (!strcmp(a, "-o") && i + 1 < argc) {
            out = argv[++i];
        } else if (!strcmp(a, "--overlay") && i + 1 < argc) {
            opt->overlay = argv[++i];
        } else if (!strcmp(a, "--json")) {
            json = 1;
        } else if (!strcmp(a, "--no-color")) {
            opt->no_color = 1;
        } else if (!strcmp(a, "--unit") && i + 1 < argc) {
            if (tool_parse_real(argv[i + 1], &opt->unit) != 0 || !(opt->unit > 0)) {
                tool_error("--unit: '%s' is not a positive number of metres", argv[i + 1]);
                return TOOL_EXIT_USAGE;
            }
            i++;
        } else if (a[0] == '-') {
            tool_error("landmarks: unknown option or missing value '%s'", a);
            return usage(stderr);
        } else if (!in) {
            in = a;
        } else {
            tool_error("landmarks: unexpected argument '%s'", a);
            return usage(stderr);
        }
    }
    if (!in) {
        tool_error("landmarks: SCAN.fsg is required");
        return usage(stderr);
    }
    {
        const char *outs[2], *ins[1];
        outs[0] = out;
        outs[1] = opt->overlay;
        ins[0] = in;
        if ((f = tool_check_files(outs, 2, ins, 1)) != 0)
            return f;
    }
    tool_detect_preload(opt);
    if (!(scan = tool_load_scan(in)))
        return TOOL_EXIT_FAIL;
    tool_detect_warm(opt, scan->has_color); /* beside the model's load */
    /* landmarks has no --landmarks: the hint names the command that has */
    if (tool_detect_hinted(&det, scan, opt, in,
                           tool_detect_would_use_dlib(opt)
                               ? "try --detector geometric, or write the points in a landmarks file for fit "
                                 "--landmarks FILE.fsl"
                               : "write the points in a landmarks file for fit --landmarks FILE.fsl") != 0) {
        free(scan);
        return TOOL_EXIT_FAIL;
    }
    free(scan);
    if (out && tool_save_landmarks(&det.found.lm, out) != 0)
        return TOOL_EXIT_FAIL;
    if (json) {
        print_json(&det);
    } else if (out) {
        printf("%s: the eyes, mouth corners and nose tip (detector %s) -> %s (confidence", tool_esc(in),
               tool_detector_name(det.used), tool_esc(out));
        for (f = 0; f <= FSP_FEATURE_COUNT; f++)
            printf(" %.2f", det.found.confidence[f]);
        printf(")\n");
    } else {
        printf("facespline-landmarks 1\n# detected on %s by the %s detector: NAME ROW COL, then the confidence\n",
               tool_esc(in), tool_detector_name(det.used));
        for (f = 0; f < FSP_FEATURE_COUNT; f++)
            printf("%s %.6g %.6g # %.2f\n", fsp_feature_name((fsp_feature)f), det.found.lm.row[f],
                   det.found.lm.col[f], det.found.confidence[f]);
        printf("nose_tip %.6g %.6g # %.2f\n", det.found.nose_row, det.found.nose_col,
               det.found.confidence[FSP_FEATURE_NOSE_TIP]);
    }
    return TOOL_EXIT_OK;
}
