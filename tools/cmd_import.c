/* tools/cmd_import.c — facerender import: a mesh (OBJ, PLY, VTK) to a range grid through the
 * virtual cylindrical scanner, with colours from the mesh or its texture image. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "files.h"
#include "image.h"
#include "tool.h"

static int usage(FILE *f)
{
    fprintf(f, "usage: facerender import MESH.{obj,ply,vtk} -o SCAN.fsg [--rows R] [--cols C]\n"
               "                         [--texture IMAGE.png] [--axis X Z | --axis auto]\n");
    return f == stdout ? TOOL_EXIT_OK : TOOL_EXIT_USAGE;
}

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), k = strlen(suffix);
    return n >= k && !strcmp(s + n - k, suffix);
}

/* Reads a mesh file into heap buffers (count pass, then store pass). */
static int load_mesh(fsp_mesh *m, const char *path)
{
    size_t len;
    char *buf = tool_read_file(path, &len);
    fsp_diag diag = { 0, 0, "", "" };
    fsp_result r;
    int vtk = ends_with(path, ".vtk"), ply = ends_with(path, ".ply");
    fsp_result (*read)(fsp_mesh *, const char *, size_t, fsp_diag *) =
        vtk ? fsp_mesh_read_vtk : ply ? fsp_mesh_read_ply : fsp_mesh_read_obj;
    if (!buf)
        return -1;
    if (!vtk && !ply && !ends_with(path, ".obj")) {
        tool_error("%s: unknown mesh format (expected .obj, .ply or .vtk)", path);
        free(buf);
        return -1;
    }
    memset(m, 0, sizeof *m);
    r = read(m, buf, len, &diag);
    if (r == FSP_OK) {
        int nv = m->nvertices, nt = m->ntriangles, nvt = m->nvt;
        m->max_vertices = nv;
        m->max_triangles = nt;
        m->max_vt = nvt;
        m->positions = malloc(sizeof *m->positions * (size_t)nv);
        m->texcoords = malloc(sizeof *m->texcoords * (size_t)nv);
        m->colors = malloc(sizeof *m->colors * (size_t)nv);
        m->triangles = malloc(sizeof *m->triangles * (size_t)nt);
        m->vt = nvt ? malloc(sizeof *m->vt * (size_t)nvt) : NULL;
        if (!m->positions || !m->texcoords || !m->colors || !m->triangles || (nvt && !m->vt)) {
            tool_error("%s: out of memory", path);
            free(buf);
            return -1;
        }
        r = read(m, buf, len, &diag);
    }
    free(buf);
    if (r != FSP_OK) {
        tool_report(path, r, &diag);
        return -1;
    }
    return 0;
}

static void free_mesh(fsp_mesh *m)
{
    free(m->positions);
    free(m->texcoords);
    free(m->colors);
    free(m->triangles);
    free(m->vt);
}

int cmd_import(int argc, char **argv)
{
    static fsp_scan scan;
    fsp_cylinder_desc d;
    fsp_mesh mesh;
    fsp_diag diag = { 0, 0, "", "" };
    fsp_result r;
    tool_image tex;
    const char *in = NULL, *out = NULL, *texture = NULL;
    fsp_real (*st)[2];
    int i, st_code;
    long n;
    memset(&d, 0, sizeof d);
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help"))
            return usage(stdout);
        if (!strcmp(a, "-o") && i + 1 < argc) {
            out = argv[++i];
        } else if (!strcmp(a, "--texture") && i + 1 < argc) {
            texture = argv[++i];
        } else if ((!strcmp(a, "--rows") || !strcmp(a, "--cols")) && i + 1 < argc) {
            if (tool_parse_int(argv[i + 1], 2, 512, &n) != 0) {
                tool_error("%s: '%s' is not an integer in 2..512", a, argv[i + 1]);
                return TOOL_EXIT_USAGE;
            }
            if (!strcmp(a, "--rows"))
                d.rows = (int)n;
            else
                d.cols = (int)n;
            i++;
        } else if (!strcmp(a, "--axis") && i + 1 < argc && !strcmp(argv[i + 1], "auto")) {
            d.axis_auto = 1;
            i++;
        } else if (!strcmp(a, "--axis") && i + 2 < argc) {
            if (tool_parse_real(argv[i + 1], &d.axis_x) != 0 || tool_parse_real(argv[i + 2], &d.axis_z) != 0) {
                tool_error("--axis: expected two numbers X Z, or auto");
                return TOOL_EXIT_USAGE;
            }
            i += 2;
        } else if (a[0] == '-') {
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
    {
        const char *outs[1], *ins[2];
        outs[0] = out;
        ins[0] = in;
        ins[1] = texture;
        if (tool_check_files(outs, 1, ins, 2) != 0)
            return TOOL_EXIT_USAGE;
    }
    if (load_mesh(&mesh, in) != 0)
        return TOOL_EXIT_FAIL;
    if (texture && !mesh.has_texcoords) {
        tool_error("%s: the mesh has no texture coordinates for --texture", in);
        free_mesh(&mesh);
        return TOOL_EXIT_FAIL;
    }
    if (texture && tool_image_read_png(&tex, texture) != 0) {
        free_mesh(&mesh);
        return TOOL_EXIT_FAIL;
    }
    st = malloc(sizeof *st * FSP_SCAN_MAX_SAMPLES);
    if (!st) {
        tool_error("out of memory");
        return TOOL_EXIT_FAIL;
    }
    r = fsp_scan_from_mesh(&scan, st, &mesh, &d, &diag);
    st_code = TOOL_EXIT_OK;
    if (r != FSP_OK) {
        tool_report(in, r, &diag);
        st_code = TOOL_EXIT_FAIL;
    } else {
        if (texture) {
            for (i = 0; i < scan.rows * scan.cols; i++)
                if (scan.valid[i])
                    tool_image_sample(&tex, st[i][0], st[i][1], scan.rgb[i]);
            scan.has_color = 1;
        }
        if (tool_save_scan(&scan, out) != 0)
            st_code = TOOL_EXIT_FAIL;
        else
            printf("%s: %d vertices, %d triangles -> %s: %d x %d grid, %d valid samples%s\n", in,
                   mesh.nvertices, mesh.ntriangles, out, scan.rows, scan.cols,
                   fsp_scan_count_valid(&scan), scan.has_color ? ", with colour" : "");
    }
    if (texture)
        tool_image_free(&tex);
    free(st);
    free_mesh(&mesh);
    return st_code;
}
