/* tools/cmd_facs.c — facerender pose, au, export: posing masks with FACS action units and
 * writing them for engines (OBJ, PLY, glTF 2.0 with one morph target per AU). */
#define _XOPEN_SOURCE 700 /* realpath */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "commands.h"
#include "export.h"
#include "files.h"
#include "tool.h"

static const char *value(int argc, char **argv, int *i)
{
    if (*i + 1 >= argc) {
        tool_error("%s needs a value", argv[*i]);
        return NULL;
    }
    return argv[++*i];
}

/* The AU table: --au-table FILE, or the built-in default. */
static int load_table(fsp_au_table *t, const char *path)
{
    char *buf;
    size_t len;
    fsp_diag d;
    fsp_result r;
    if (!path) {
        r = fsp_au_table_default(t);
        if (r != FSP_OK) {
            tool_error("the built-in AU table does not read: %s", fsp_result_string(r));
            return -1;
        }
        return 0;
    }
    if (!(buf = tool_read_file_max(path, &len, TOOL_MAX_SMALL_FILE)))
        return -1;
    memset(&d, 0, sizeof d);
    r = fsp_au_table_read(t, buf, len, &d);
    free(buf);
    if (r != FSP_OK) {
        tool_report(path, r, &d);
        return -1;
    }
    return 0;
}

/* Options shared by pose and export: which AUs at which intensities. */
typedef struct pose_opts {
    const char *exprs[16];
    int nexprs;
    const char *aus[16];
    int naus;
    const char *table;
    const char *seq;        /* --seq FILE.fsq, sampled at --frame */
    long frame;
} pose_opts;

/* 1 when argv[*i] is a pose option (consumed), 0 when not, -1 on a usage error. */
static int pose_option(pose_opts *o, int argc, char **argv, int *i)
{
    const char *a = argv[*i];
    if (!strcmp(a, "--expr") || !strcmp(a, "--au")) {
        int expr = !strcmp(a, "--expr");
        const char *v = value(argc, argv, i);
        if (!v)
            return -1;
        if ((expr ? o->nexprs : o->naus) >= 16) {
            tool_error("%s: at most 16 times", a);
            return -1;
        }
        if (expr)
            o->exprs[o->nexprs++] = v;
        else
            o->aus[o->naus++] = v;
        return 1;
    }
    if (!strcmp(a, "--au-table")) {
        if (!(o->table = value(argc, argv, i)))
            return -1;
        return 1;
    }
    if (!strcmp(a, "--seq")) {
        if (!(o->seq = value(argc, argv, i)))
            return -1;
        return 1;
    }
    if (!strcmp(a, "--frame")) {
        const char *v = value(argc, argv, i);
        if (!v)
            return -1;
        if (tool_parse_int(v, 0, 100000000L, &o->frame) != 0) {
            tool_error("--frame: '%s' is not a frame number", v);
            return -1;
        }
        return 1;
    }
    return 0;
}

/* Adds the intensities of sequence `path` at `frame`. */
static int seq_weights(fsp_au_weights *w, const fsp_au_table *t, const char *path, long frame)
{
    static fsp_seq seq;
    fsp_au_weights s;
    char *buf;
    size_t len;
    fsp_diag d;
    fsp_result r;
    int a;
    if (!(buf = tool_read_file_max(path, &len, TOOL_MAX_SMALL_FILE)))
        return -1;
    memset(&d, 0, sizeof d);
    r = fsp_seq_read(&seq, buf, len, t, &d);
    free(buf);
    if (r != FSP_OK) {
        tool_report(path, r, &d);
        return -1;
    }
    fsp_seq_sample(&s, &seq, (int)frame);
    for (a = 0; a < FSP_AU_MAX; a++)
        w->w[a] += s.w[a];
    return 0;
}

static int pose_weights(fsp_au_weights *w, const fsp_au_table *t, const pose_opts *o)
{
    int k;
    fsp_au_weights_clear(w);
    if (o->seq && seq_weights(w, t, o->seq, o->frame) != 0)
        return -2;
    for (k = 0; k < o->nexprs; k++) {
        fsp_result r = fsp_au_weights_add_expr(w, t, o->exprs[k], 1.0);
        if (r != FSP_OK) {
            int e;
            tool_error("--expr: '%s' is not an expression of the AU table (%s)", o->exprs[k],
                       fsp_result_string(r));
            fprintf(stderr, "expressions:");
            for (e = 0; e < t->nexpr; e++)
                fprintf(stderr, " %s", tool_esc(t->expr[e].name));
            fprintf(stderr, "\n");
            return -1;
        }
    }
    for (k = 0; k < o->naus; k++) {
        fsp_diag d;
        fsp_result r;
        memset(&d, 0, sizeof d);
        r = fsp_au_weights_parse(w, t, o->aus[k], strlen(o->aus[k]), &d);
        if (r != FSP_OK) {
            tool_error("--au '%s': column %d: %s (%s)", o->aus[k], d.column, d.message,
                       fsp_result_string(r));
            return -1;
        }
    }
    return 0;
}

/* ---- pose ---- */

static int usage_pose(FILE *f)
{
    fprintf(f, "usage: facerender pose MASK.fsm (--expr NAME | --au ID=W,ID=W ... | --seq FILE.fsq --frame N)\n"
               "                       [--au-table FILE.fau] -o POSED.fsm\n"
               "Moves the mask's control points by the action units (face-frame displacements of\n"
               "the AU table, the built-in one by default); --expr and --au may be repeated, and\n"
               "they add to each other and to frame N (default 0) of the sequence.\n");
    return f == stdout ? TOOL_EXIT_OK : TOOL_EXIT_USAGE;
}

int cmd_pose(int argc, char **argv)
{
    static fsp_mask mask, posed;
    static fsp_au_table table;
    pose_opts o;
    fsp_au_weights w;
    const char *in = NULL, *out = NULL;
    fsp_result r;
    int i, k;
    memset(&o, 0, sizeof o);
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help"))
            return usage_pose(stdout);
        if ((k = pose_option(&o, argc, argv, &i)) < 0)
            return usage_pose(stderr);
        if (k)
            continue;
        if (!strcmp(argv[i], "-o")) {
            if (!(out = value(argc, argv, &i)))
                return usage_pose(stderr);
        } else if (argv[i][0] == '-' || in) {
            tool_error("pose: unexpected argument '%s'", argv[i]);
            return usage_pose(stderr);
        } else
            in = argv[i];
    }
    if (!in || !out || (o.nexprs == 0 && o.naus == 0 && !o.seq)) {
        tool_error("pose needs MASK.fsm, -o POSED.fsm and --expr, --au or --seq");
        return usage_pose(stderr);
    }
    {
        const char *outs[1], *ins[3];
        outs[0] = out;
        ins[0] = in;
        ins[1] = o.table;
        ins[2] = o.seq;
        if ((k = tool_check_files(outs, 1, ins, 3)) != 0)
            return k;
    }
    /* The posed mask is for export and render, which work in 32-bit floats. */
    if (load_table(&table, o.table) != 0 || tool_load_mask_float(&mask, in) != 0)
        return TOOL_EXIT_FAIL;
    if ((k = pose_weights(&w, &table, &o)) != 0)
        return k == -2 ? TOOL_EXIT_FAIL : TOOL_EXIT_USAGE;
    r = fsp_facs_pose(&posed, &mask, &table, &w);
    if (r != FSP_OK) {
        tool_error("%s: cannot pose: %s (the four characteristic control points span no face frame)",
                   in, fsp_result_string(r));
        return TOOL_EXIT_FAIL;
    }
    return tool_save_mask_from(&posed, out, in) == 0 ? TOOL_EXIT_OK : TOOL_EXIT_FAIL;
}

/* ---- au ---- */

static int usage_au(FILE *f)
{
    fprintf(f, "usage: facerender au --list [--au-table FILE.fau]\n"
               "       facerender au --print-default\n"
               "       facerender au learn --neutral MESH --shape AU=MESH ... -o TABLE.fau\n"
               "Lists the action units and expressions of an AU table, prints the built-in\n"
               "table (also installed as share/facespline/default.fau), or learns a table from\n"
               "blend shapes ('facerender au learn --help').\n");
    return f == stdout ? TOOL_EXIT_OK : TOOL_EXIT_USAGE;
}

int cmd_au(int argc, char **argv)
{
    static fsp_au_table t;
    const char *table = NULL;
    int list = 0, print = 0, i, a, j;
    if (argc >= 2 && !strcmp(argv[1], "learn"))
        return cmd_au_learn(argc - 1, argv + 1);
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help"))
            return usage_au(stdout);
        if (!strcmp(argv[i], "--list"))
            list = 1;
        else if (!strcmp(argv[i], "--print-default"))
            print = 1;
        else if (!strcmp(argv[i], "--au-table")) {
            if (!(table = value(argc, argv, &i)))
                return usage_au(stderr);
        } else {
            tool_error("au: unexpected argument '%s'", argv[i]);
            return usage_au(stderr);
        }
    }
    if (list + print != 1 || (print && table)) {
        tool_error("au needs one of --list [--au-table FILE] or --print-default");
        return usage_au(stderr);
    }
    if (print) {
        size_t len;
        const char *text = fsp_au_default_text(&len);
        fwrite(text, 1, len, stdout);
        return fflush(stdout) == 0 && !ferror(stdout) ? TOOL_EXIT_OK : TOOL_EXIT_FAIL;
    }
    if (load_table(&t, table) != 0)
        return TOOL_EXIT_FAIL;
    printf("%-5s %-22s %4s  %s\n", "AU", "name", "cps", "ARKit");
    for (a = 0; a < t.nau; a++) {
        const char *ark = fsp_au_arkit_name(t.au[a].id);
        printf("%-5s %-22s %4d  %s\n", t.au[a].id, tool_esc(t.au[a].name), t.au[a].ncp, ark ? ark : "-");
    }
    printf("\nexpressions:\n");
    for (a = 0; a < t.nexpr; a++) {
        printf("%-12s", tool_esc(t.expr[a].name));
        if (t.expr[a].nuse == 0)
            printf(" (no AU)");
        for (j = 0; j < t.expr[a].nuse; j++)
            printf(" %s=%g", t.expr[a].use[j].id, t.expr[a].use[j].weight);
        printf("\n");
    }
    return TOOL_EXIT_OK;
}

/* ---- export ---- */

static int usage_export(FILE *f)
{
    fprintf(f, "usage: facerender export MASK.fsm -o FILE.{obj,ply,gltf,glb} [--resolution U W]\n"
               "                         [--expr NAME | --au ID=W,... | --seq FILE.fsq --frame N]\n"
               "                         [--au-table FILE.fau]\n"
               "                         [--morph-targets] [--names au|arkit] [--no-texture] [--no-trims]\n"
               "Writes the tessellated mask (normals, texture coordinates, the texture referenced)\n"
               "with the trim holes cut along the trim curves (--no-trims: the whole surface)\n"
               "posed by --expr / --au. With --morph-targets (glTF only) the mesh stays neutral and\n"
               "gets one morph target per AU of the table, its weights set by --expr / --au.\n");
    return f == stdout ? TOOL_EXIT_OK : TOOL_EXIT_USAGE;
}

static const char *extension(const char *path)
{
    const char *dot = strrchr(path, '.'), *slash = strrchr(path, '/');
    if (!dot || (slash && dot < slash))
        return "";
    return dot + 1;
}

/* The folder of a path ("." for none) into out. */
static void dir_of(const char *path, char *out, size_t cap)
{
    const char *slash = strrchr(path, '/');
    if (!slash)
        snprintf(out, cap, ".");
    else if (slash == path)
        snprintf(out, cap, "/");
    else
        snprintf(out, cap, "%.*s", (int)(slash - path), path);
}

/* The mask's texture as a path usable from the current folder, or 0 when it has none. */
static int texture_path(const fsp_mask *mask, const char *mask_path, char *out, size_t cap)
{
    char dir[2048];
    if (!mask->texture[0])
        return 0;
    if (mask->texture[0] == '/') {
        snprintf(out, cap, "%s", mask->texture);
        return 1;
    }
    dir_of(mask_path, dir, sizeof dir);
    snprintf(out, cap, "%s/%s", dir, mask->texture);
    return 1;
}

/* Writes the material library beside the OBJ into o (not committed: it is committed with
 * the OBJ). */
static int write_obj_mtl(tool_out *o, const char *out, const char *texture_uri)
{
    char mtl[4096];
    const char *ext = extension(out);
    snprintf(mtl, sizeof mtl, "%.*smtl", (int)(ext - out), out);
    if (tool_out_open(o, mtl) != 0)
        return -1;
    if (tool_write_mtl(o->f, texture_uri) != 0) {
        tool_out_abort(o);
        tool_error("%s: write failed", mtl);
        return -1;
    }
    return 0;
}

int cmd_export(int argc, char **argv)
{
    static fsp_mask mask, posed;
    static fsp_au_table table;
    pose_opts o;
    fsp_au_weights w;
    tool_mesh mesh;
    tool_morphs morphs;
    tool_out of, mtlo, *group[2];
    const char *in = NULL, *out = NULL, *ext;
    int i, k, morph = 0, arkit = 0, nu = 0, nw = 0, rc = -1, kind, no_texture = 0, no_trims = 0;
    char tex[4096], uri[4096];
    unsigned char *image = NULL;
    size_t image_len = 0;
    const char *mime = NULL;
    int have_tex;
    memset(&o, 0, sizeof o);
    memset(&morphs, 0, sizeof morphs);
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help"))
            return usage_export(stdout);
        if ((k = pose_option(&o, argc, argv, &i)) < 0)
            return usage_export(stderr);
        if (k)
            continue;
        if (!strcmp(argv[i], "-o")) {
            if (!(out = value(argc, argv, &i)))
                return usage_export(stderr);
        } else if (!strcmp(argv[i], "--morph-targets")) {
            morph = 1;
        } else if (!strcmp(argv[i], "--no-texture")) {
            no_texture = 1;
        } else if (!strcmp(argv[i], "--no-trims")) {
            no_trims = 1;
        } else if (!strcmp(argv[i], "--names")) {
            const char *v = value(argc, argv, &i);
            if (!v)
                return usage_export(stderr);
            if (!strcmp(v, "arkit"))
                arkit = 1;
            else if (strcmp(v, "au") != 0) {
                tool_error("--names: '%s' is not au or arkit", v);
                return usage_export(stderr);
            }
        } else if (!strcmp(argv[i], "--resolution")) {
            long a, b;
            if (i + 2 >= argc || tool_parse_int(argv[i + 1], 2, 1024, &a) != 0 ||
                tool_parse_int(argv[i + 2], 2, 1024, &b) != 0) {
                tool_error("--resolution needs two integers U W in 2..1024");
                return usage_export(stderr);
            }
            nu = (int)a;
            nw = (int)b;
            i += 2;
        } else if (argv[i][0] == '-' || in) {
            tool_error("export: unexpected argument '%s'", argv[i]);
            return usage_export(stderr);
        } else
            in = argv[i];
    }
    if (!in || !out) {
        tool_error("export needs MASK.fsm and -o FILE");
        return usage_export(stderr);
    }
    ext = extension(out);
    if (!strcasecmp(ext, "obj"))
        kind = 0;
    else if (!strcasecmp(ext, "ply"))
        kind = 1;
    else if (!strcasecmp(ext, "gltf"))
        kind = 2;
    else if (!strcasecmp(ext, "glb"))
        kind = 3;
    else {
        tool_error("%s: the output must end in .obj, .ply, .gltf or .glb", out);
        return usage_export(stderr);
    }
    if (morph && kind < 2) {
        tool_error("--morph-targets needs a .gltf or .glb output");
        return usage_export(stderr);
    }
    {
        char mtl[4096];
        const char *outs[2], *ins[3];
        snprintf(mtl, sizeof mtl, "%.*smtl", (int)(ext - out), out);
        outs[0] = out;
        outs[1] = kind == 0 ? mtl : NULL;
        ins[0] = in;
        ins[1] = o.table;
        ins[2] = o.seq;
        if ((k = tool_check_files(outs, 2, ins, 3)) != 0)
            return k;
    }
    if (load_table(&table, o.table) != 0 || tool_load_mask(&mask, in) != 0)
        return TOOL_EXIT_FAIL;
    if ((k = pose_weights(&w, &table, &o)) != 0)
        return k == -2 ? TOOL_EXIT_FAIL : TOOL_EXIT_USAGE;
    posed = mask;
    if (!morph && (o.nexprs || o.naus || o.seq)) {
        fsp_result r = fsp_facs_pose(&posed, &mask, &table, &w);
        if (r != FSP_OK) {
            tool_error("%s: cannot pose: %s", in, fsp_result_string(r));
            return TOOL_EXIT_FAIL;
        }
    }
    if (tool_mesh_build_trims(&mesh, &posed, nu, nw, !no_trims) != 0)
        return TOOL_EXIT_FAIL;
    if (morph && tool_morphs_build(&morphs, &mesh, &mask, &table, &w, arkit) != 0)
        goto done;
    if (tool_mesh_check_finite(&mesh, morph ? &morphs : NULL, out) != 0)
        goto done;

    /* The texture, referred to relative to the output (or embedded in a .glb). */
    uri[0] = '\0';
    have_tex = !no_texture && texture_path(&mask, in, tex, sizeof tex);
    if (have_tex) {
        /* A texture that cannot be read is an error, as in render. */
        char texabs[PATH_MAX], outdir[4096], outabs[PATH_MAX];
        dir_of(out, outdir, sizeof outdir);
        if (!realpath(tex, texabs)) {
            tool_error("%s: the mask's texture cannot be read: %s; give --no-texture to export "
                       "without it", tex, strerror(errno));
            goto done;
        }
        if (!realpath(outdir, outabs)) {
            tool_error("%s: %s", outdir, strerror(errno));
            goto done;
        }
        tool_relative_path(texabs, outabs, uri, sizeof uri);
        if (kind == 3) {
            image = (unsigned char *)tool_read_file_max(tex, &image_len, TOOL_MAX_SMALL_FILE);
            if (!image)
                goto done;
            mime = tool_image_mime(image, image_len);
            if (!mime) {
                tool_error("%s: the mask's texture is not PNG or JPEG; give --no-texture to "
                           "export without it", tex);
                goto done;
            }
        }
    }

    if (tool_out_open(&of, out) != 0)
        goto done;
    group[0] = &of;
    mtlo.f = NULL;
    mtlo.tmp[0] = '\0';
    if (kind == 0) {
        /* the material library goes beside the output, named after it */
        char mtlname[4096];
        const char *base = strrchr(out, '/');
        base = base ? base + 1 : out;
        snprintf(mtlname, sizeof mtlname, "%.*smtl", (int)(strlen(base) - 3), base);
        k = tool_write_obj(of.f, &mesh, have_tex ? mtlname : NULL);
        if (k == 0 && have_tex && write_obj_mtl(&mtlo, out, uri) != 0) {
            tool_out_abort(&of);
            goto done;
        }
    } else if (kind == 1) {
        k = tool_write_ply(of.f, &mesh, have_tex ? uri : NULL);
    } else if (kind >= 2) {
        tool_gltf_desc d;
        memset(&d, 0, sizeof d);
        d.binary = kind == 3;
        d.texture_uri = have_tex && kind == 2 ? uri : NULL;
        d.image = have_tex && kind == 3 ? image : NULL;
        d.image_len = image_len;
        d.image_mime = mime;
        d.morphs = morph ? &morphs : NULL;
        k = tool_write_gltf(of.f, &mesh, &d);
    }
    if (k != 0) {
        tool_error("%s: write failed", out);
        tool_out_abort(&of);
        if (mtlo.f || mtlo.tmp[0])
            tool_out_abort(&mtlo);
        goto done;
    }
    group[1] = &mtlo;
    if (tool_out_commit_all(group, kind == 0 && have_tex ? 2 : 1) != 0)
        goto done;
    rc = 0;
done:
    free(image);
    tool_morphs_free(&morphs);
    tool_mesh_free(&mesh);
    return rc == 0 ? TOOL_EXIT_OK : TOOL_EXIT_FAIL;
}
