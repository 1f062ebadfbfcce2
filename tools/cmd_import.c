/* tools/cmd_import.c — facerender import: a mesh (OBJ, PLY, VTK, optionally gzipped) to a
 * range grid through the virtual cylindrical scanner, with colours from the mesh or its
 * texture image. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "detect.h"
#include "files.h"
#include "import.h"
#include "tool.h"

static int usage(FILE *f)
{
    fprintf(f, "usage: facerender import MESH.{obj,ply,vtk}[.gz] -o SCAN.fsg\n"
               "                         [--region auto|whole|R0:R1,C0:C1] [--rows R] [--cols C]\n"
               "                         [--texture IMAGE.png|.jpg] [--no-material] [--axis X Z | --axis auto]\n"
               "                         [--detector dlib|geometric|auto]   (--region auto) [--quiet]\n"
               "                         [--refine-points none|eyes|mouth|nose|all]   (--region auto)\n"
               "Colour: --texture, else an OBJ's own material (mtllib, usemtl, map_Kd). A stage\n"
               "bar goes to stderr when it is a terminal; --quiet turns it and the note of the\n"
               "image used off.\n  %s\n", tool_detector_help());
    return f == stdout ? TOOL_EXIT_OK : TOOL_EXIT_USAGE;
}

int cmd_import(int argc, char **argv)
{
    tool_import_opts o;
    tool_import_info info;
    const char *in = NULL, *out = NULL;
    const char *ins[2], *outs[1];
    fsp_scan *scan;
    tool_progress prog;
    int i, region_given = 0, rc;
    memset(&o, 0, sizeof o);
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        int k;
        if (!strcmp(a, "--help"))
            return usage(stdout);
        if (!strcmp(a, "-o") && i + 1 < argc) {
            out = argv[++i];
            continue;
        }
        if (!strcmp(a, "--quiet")) {
            o.quiet = 1;
            continue;
        }
        region_given |= !strcmp(a, "--region");
        k = tool_import_option(&o, argc, argv, &i);
        if (k < 0)
            return TOOL_EXIT_USAGE;
        if (k > 0)
            continue;
        if (a[0] == '-') {
            tool_error("import: unknown option or missing value '%s'", a);
            return usage(stderr);
        } else if (!in) {
            in = a;
        } else {
            tool_error("import: unexpected argument '%s'", a);
            return usage(stderr);
        }
    }
    if (!in || !out) {
        tool_error("import: MESH and -o SCAN.fsg are required");
        return usage(stderr);
    }
    if (o.legacy && region_given) {
        tool_error("import: --region cuts the head scanner's grid; --axis scans about the "
                   "mesh's own y axis instead: give one of them");
        return TOOL_EXIT_USAGE;
    }
    ins[0] = in;
    ins[1] = o.texture;
    outs[0] = out;
    if ((rc = tool_check_files(outs, 1, ins, 2)) != 0)
        return rc;
    tool_progress_begin(&prog, TOOL_IMPORT_STAGES, o.quiet);
    o.progress = &prog;
    scan = tool_import(in, &o, &info);
    tool_progress_end(&prog);
    if (!scan)
        return TOOL_EXIT_FAIL;
    rc = tool_save_scan(scan, out);
    if (rc == 0) {
        printf("%s: %d vertices, %d triangles -> %s: %d x %d grid, %d valid samples%s\n", tool_esc(in),
               info.nvertices, info.ntriangles, tool_esc(out), scan->rows, scan->cols,
               fsp_scan_count_valid(scan), scan->has_color ? ", with colour" : "");
        if (!info.legacy) {
            const fsp_head_frame *f = &info.frame;
            const double deg = 57.29577951308232;
            printf("  head frame: axis through (%.4g, %.4g, %.4g) up (%.4f, %.4f, %.4f), "
                   "face toward (%.4f, %.4f, %.4f)\n",
                   f->origin[0], f->origin[1], f->origin[2], f->y[0], f->y[1], f->y[2], f->z[0],
                   f->z[1], f->z[2]);
            printf("  window: heights %.4g .. %.4g, angles %.1f .. %.1f degrees\n",
                   info.window.y_top, info.window.y_bottom, deg * info.window.theta0,
                   deg * info.window.theta1);
            if (info.cavity)
                printf("  open mouth: %d samples seen through it (behind the lips) left out\n",
                       info.cavity);
        }
    }
    free(scan);
    return rc == 0 ? TOOL_EXIT_OK : TOOL_EXIT_FAIL;
}
