/* tools/cmd_landmarks.c — facerender landmarks: the automatic characteristic points of a
 * range grid, as a landmarks file or JSON. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "files.h"
#include "tool.h"

static int usage(FILE *f)
{
    fprintf(f, "usage: facerender landmarks SCAN.fsg [-o FILE.fsl] [--json] [--no-color] [--unit METRES]\n");
    return f == stdout ? TOOL_EXIT_OK : TOOL_EXIT_USAGE;
}

static void print_point(const char *name, double row, double col, const double xyz[3], double conf, int last)
{
    printf("  \"%s\": {\"row\": %.6g, \"col\": %.6g, \"xyz\": [%.9g, %.9g, %.9g], \"confidence\": %.3g}%s\n", name,
           row, col, xyz[0], xyz[1], xyz[2], conf, last ? "" : ",");
}

int cmd_landmarks(int argc, char **argv)
{
    fsp_scan *scan;
    fsp_landmarks_detect_desc desc;
    fsp_landmarks_found found;
    fsp_diag diag = { 0, 0, -1, "", "" };
    fsp_result r;
    const char *in = NULL, *out = NULL;
    int i, json = 0, f;
    size_t size;
    void *work;
    memset(&desc, 0, sizeof desc);
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help"))
            return usage(stdout);
        if (!strcmp(a, "-o") && i + 1 < argc) {
            out = argv[++i];
        } else if (!strcmp(a, "--json")) {
            json = 1;
        } else if (!strcmp(a, "--no-color")) {
            desc.no_color = 1;
        } else if (!strcmp(a, "--unit") && i + 1 < argc) {
            if (tool_parse_real(argv[i + 1], &desc.unit) != 0 || !(desc.unit > 0)) {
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
        const char *outs[1], *ins[1];
        outs[0] = out;
        ins[0] = in;
        if ((f = tool_check_files(outs, 1, ins, 1)) != 0)
            return f;
    }
    if (!(scan = tool_load_scan(in)))
        return TOOL_EXIT_FAIL;
    size = fsp_landmarks_detect_work_size(scan->rows, scan->cols);
    work = malloc(size ? size : 1);
    if (!work) {
        tool_error("out of memory");
        free(scan);
        return TOOL_EXIT_FAIL;
    }
    r = fsp_landmarks_detect(&found, scan, &desc, work, size, &diag);
    free(work);
    free(scan);
    if (r != FSP_OK) {
        tool_report(in, r, &diag);
        return TOOL_EXIT_FAIL;
    }
    if (out && tool_save_landmarks(&found.lm, out) != 0)
        return TOOL_EXIT_FAIL;
    if (json) {
        printf("{\n");
        for (f = 0; f < FSP_FEATURE_COUNT; f++)
            print_point(fsp_feature_name((fsp_feature)f), found.lm.row[f], found.lm.col[f], found.xyz[f],
                        found.confidence[f], 0);
        print_point("nose_tip", found.nose_row, found.nose_col, found.xyz[FSP_FEATURE_NOSE_TIP],
                    found.confidence[FSP_FEATURE_NOSE_TIP], 1);
        printf("}\n");
    } else if (out) {
        printf("%s: the eyes, mouth corners and nose tip -> %s (confidence", tool_esc(in), tool_esc(out));
        for (f = 0; f <= FSP_FEATURE_COUNT; f++)
            printf(" %.2f", found.confidence[f]);
        printf(")\n");
    } else {
        printf("facespline-landmarks 1\n# detected on %s: NAME ROW COL, then the confidence\n", tool_esc(in));
        for (f = 0; f < FSP_FEATURE_COUNT; f++)
            printf("%s %.6g %.6g # %.2f\n", fsp_feature_name((fsp_feature)f), found.lm.row[f], found.lm.col[f],
                   found.confidence[f]);
        printf("nose_tip %.6g %.6g # %.2f\n", found.nose_row, found.nose_col, found.confidence[FSP_FEATURE_NOSE_TIP]);
    }
    return TOOL_EXIT_OK;
}
