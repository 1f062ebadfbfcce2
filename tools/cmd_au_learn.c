/* tools/cmd_au_learn.c — facerender au learn: action units measured from blend shapes.
 *
 * The neutral mesh is imported as `facerender import` does it (head frame, full turn, the
 * face window from the characteristic points found on a coarse grid, scanned at R x C),
 * its characteristic points are found on that grid (or read from --landmarks) and it is
 * fitted with pinned parameters, without correction. Every blend shape is then measured
 * on the neutral's grid, in one of two ways (--sample):
 *
 *  - topology (the default): every sample of the neutral is a point of some triangle at
 *    some barycentric coordinates and the shape's sample is the same point of the same
 *    triangle of the shape: the neutral's own samples, followed as they move. A blend
 *    shape keeps the neutral's faces (checked), so this is the skin point's own motion.
 *  - rays: the shape is scanned with the neutral's scanner settings — the
 *    same head frame and sample spacing, over the neutral's window and a margin round it —
 *    as a second scan of the same head would be. Each hit is a skin point of the shape;
 *    the same point of the neutral (the shapes share its vertices) is where that skin
 *    was, and its place on the neutral's grid gives the sample its parameters; the sample
 *    is the vertices' displacement at that point of the triangle. A ray that
 *    passes between opened lips meets teeth, tongue or the inside of the lips, which the
 *    neutral's scan never saw: such hits (their neutral point more than --behind eye
 *    distances behind the neutral's surface) are gaps, not data.
 *
 * Either way a sample is a skin point's displacement (shape minus neutral) at the
 * neutral's parameters of that skin point, and those displacements are fitted with the
 * neutral's parameters and --smooth's term; the fit is linear in the data, so this is the
 * difference of the shape's and the neutral's fits (both at that term) where the samples
 * are the same, and where the shape has gaps the smoothness term carries the neighbours'
 * displacement into them. The neutral's own fit, which gives only the face frame, takes a
 * light term (LEARN_NEUTRAL_SMOOTH). The AU is that
 * control-point displacement in the neutral mask's face frame: an expression carried by
 * another identity gives the same AU. Topology needs no second scan and sees exactly the
 * skin the neutral's fit saw, wherever it moves; rays see what a scanner sees of the
 * expression (skin that an opened jaw pulls out of the window is still scanned in the
 * margin, skin it uncovers is scanned at all, and is data only where the neutral saw it).
 * Topology is the default: on ICT-FaceKit expressions carried by random identities its
 * AUs transfer closer (bench/autransfer.sh, docs/facs.md). Both give a skin point's motion along the surface, which a plain re-scan with
 * fixed parameters cannot (it would measure motion along the rays only: no brow would
 * rise, no lid close).
 *
 * Each AU's line reports how faithfully it reproduces the shape: its residual, the rms of
 * the AU's surface displacement at every sample's parameters minus the sample's own
 * displacement, relative to the rms of the latter (0: the shape's motion exactly, 1: none
 * of it), for the AU as written (the control points make_au keeps) and for the fit before
 * that cut (what the smoothness term costs). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "detect.h"
#include "files.h"
#include "import.h"
#include "template.h"
#include "tool.h"

#define LEARN_MAX_SHAPES 48
/* A control point belongs to an AU when it moves at least this fraction of the AU's
 * largest displacement (at most FSP_AU_CP_MAX of them, the largest). */
#define LEARN_KEEP_FRACTION 0.02
/* --behind's default, in eye distances: how far behind the neutral's scanned surface the
 * neutral's point of a hit may lie and still count as seen. On the ICT-FaceKit shapes a
 * seen point lies on the scan to within 0.003 (99.9 % of them: the scan's interpolation),
 * while the teeth, tongue and inner lips a ray meets between the opened lips of jawOpen
 * lie 0.05 to 0.7 behind it, the lid skin folded into the crease that eyeBlink unfolds
 * 0.02 to 0.3. */
#define LEARN_BEHIND_DEFAULT 0.02
/* --smooth's default for au learn: the thin-plate term on each shape's solve, relative to
 * the data term. Least squares alone fits a narrow field (a
 * brow, a lid) by a peak with control points of the opposite sign beside it, and where the
 * field sits a fraction of a knot span elsewhere on another head, weight moves between
 * them; the term damps them, at the cost of reproducing the shape's motion less exactly
 * (the residual each AU reports). Chosen on random identities carrying the generic head's
 * deltas (train00-09, bench/autransfer.sh, the neutral at LEARN_NEUTRAL_SMOOTH): at 0.01,
 * 0.1 and 0.3 the surface fields' transfer difference is 0.171, 0.168, 0.167 (the
 * control points' 0.218, 0.205, 0.198) and the generic head's mean residual 0.220, 0.222,
 * 0.227: 0.1 is the last step whose gain in transfer exceeds its loss in fidelity (0.01 ->
 * 0.1: -0.003 against +0.002; 0.1 -> 0.3: -0.001 against +0.005). `fit`'s own default
 * (auto: only where the data decide no control point) is --smooth auto. */
#define LEARN_SMOOTH_DEFAULT 0.1
/* The neutral's fit, whose only use is the face frame (its characteristic points, the eye
 * distance the AUs are measured in), takes a light term whatever --smooth says: a heavy
 * one pulls the surface at the eye centres inwards (the generic ICT head's eye distance
 * 6.773 at 0.01, 6.403 at 0.3, where the mask `fit` makes of it has 6.695), and the AUs, in
 * that unit, would then move a mask fitted by `fit` by 5 % more than the shape did. */
#define LEARN_NEUTRAL_SMOOTH 1e-2
/* What a blend shape may do to the neutral, or it is refused, naming the shape:
 *  - keep its faces: the same triangles with the same vertex numbers (the same vertex
 *    count is not enough: a mesh renumbered or re-triangulated moves "vertices" across the
 *    head);
 *  - move some vertex: a shape equal to the neutral, or one that moves nothing the face
 *    window sees (the learned AU's largest displacement below LEARN_MIN_AU eye distances,
 *    the fit's rounding), is no AU;
 *  - move no vertex by more than LEARN_MAX_MOVE times the head's size, the diagonal of the
 *    neutral's bounding box. The ICT-FaceKit's largest expression motion, jawOpen's chin,
 *    is 0.088 of it (4.2 of 47.5 units); a vertex moved further is a stray or a shape of
 *    another mesh. The bound scales with the head: it holds in any unit. */
#define LEARN_MAX_MOVE 0.25
#define LEARN_MIN_AU 1e-6

typedef enum learn_sample { SAMPLE_TOPOLOGY, SAMPLE_RAYS } learn_sample;

typedef struct learn_opts {
    const char *neutral, *out, *landmarks;
    const char *path[LEARN_MAX_SHAPES];
    char id[LEARN_MAX_SHAPES][FSP_AU_ID_MAX];
    int nshapes;
    tool_import_opts import; /* --rows, --cols, --region */
    double smooth;
    learn_sample sample;
    double behind;           /* eye distances, --sample rays only */
    int behind_given;
    int registered;          /* registered parameters (the default), else pinned */
    int param_given;         /* --param */
    const char *template_path; /* --template; NULL: the built-in template */
} learn_opts;

static int usage(FILE *f)
{
    fprintf(f, "usage: facerender au learn --neutral MESH --shape AU=MESH [--shape AU=MESH ...] -o TABLE.fau\n"
               "                           [--landmarks FILE.fsl] [--rows R] [--cols C]\n"
               "                           [--region auto|whole|R0:R1,C0:C1] [--smooth auto|LAMBDA]\n"
               "                           [--sample topology|rays] [--behind D] [--quiet]\n"
               "                           [--param pinned|registered] [--template FILE.fst]\n"
               "                           [--detector dlib|geometric|auto] [--refine-points none|eyes|mouth|nose|all]\n"
               "Learns action units from blend shapes of a neutral mesh. The neutral is imported as\n"
               "`facerender import` does it, its characteristic points are found (or read from\n"
               "--landmarks: points on that grid) and it is fitted with registered parameters (below).\n"
               "Each shape is followed at\n"
               "the neutral's samples (--sample topology, the default) or scanned with the neutral's\n"
               "scanner settings (--sample rays; hits on points the neutral's scan did not see, more\n"
               "than D eye distances behind it, default %g, are gaps). Shapes share the neutral's\n"
               "vertices and faces. Each shape's fit takes a smoothness term of weight LAMBDA (default\n"
               "%g; auto: only where the data decide no control point, as fit's default; the neutral's\n"
               "fit, which gives the face frame, always %g). Each AU's line gives its residual: the\n"
               "rms of its surface displacement at the neutral's samples minus the shape's own motion\n"
               "there, relative to that motion (0: exact; in brackets the fit's, before the table\n"
               "keeps the largest control points).\n"
               "Registered parameters (the default) are the pinned ones corrected by registering the\n"
               "neutral to the built-in template (data/share/ict.fst: the ICT-FaceKit generic head)\n"
               "or --template FILE.fst, as `fit` does by default; where the default registration\n"
               "refuses the neutral, it is pinned and the report says why (--param registered: an\n"
               "error). --param pinned: the pinned parameters, for masks fitted --param pinned.\n"
               "A stage bar goes to stderr when it is a terminal (not with --quiet).\n"
               "AU is a FACS identifier: 1, 12L, 20R, ...\n%s\n",
            LEARN_BEHIND_DEFAULT, LEARN_SMOOTH_DEFAULT, LEARN_NEUTRAL_SMOOTH, tool_detector_help());
    return f == stdout ? TOOL_EXIT_OK : TOOL_EXIT_USAGE;
}

static int parse_args(learn_opts *o, int argc, char **argv)
{
    int i, k;
    memset(o, 0, sizeof *o);
    o->sample = SAMPLE_TOPOLOGY;
    o->smooth = LEARN_SMOOTH_DEFAULT;
    o->behind = LEARN_BEHIND_DEFAULT;
    o->registered = 1;
    o->import.no_material = 1; /* colour plays no part in an AU */
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        int used;
        if (!strcmp(a, "--help"))
            return usage(stdout) + 100;
        if (!strcmp(a, "--axis") || !strcmp(a, "--texture")) {
            /* import's, but not au learn's: the shapes are scanned with the head scanner's
             * frame and window, and colour plays no part in an AU */
            tool_error("au learn: %s is an import option au learn does not take (it scans with the "
                       "head scanner, as `facerender import` without --axis)", a);
            return TOOL_EXIT_USAGE;
        }
        if (!strcmp(a, "--quiet")) {
            o->import.quiet = 1;
            continue;
        }
        used = tool_import_option(&o->import, argc, argv, &i);
        if (used < 0)
            return TOOL_EXIT_USAGE;
        if (used)
            continue;
        if (i + 1 >= argc) {
            tool_error("au learn: unknown option or missing value '%s'", a);
            return TOOL_EXIT_USAGE;
        }
        if (!strcmp(a, "--neutral")) {
            o->neutral = argv[++i];
        } else if (!strcmp(a, "-o")) {
            o->out = argv[++i];
        } else if (!strcmp(a, "--landmarks")) {
            o->landmarks = argv[++i];
        } else if (!strcmp(a, "--shape")) {
            const char *v = argv[++i], *eq = strchr(v, '=');
            size_t idlen = eq ? (size_t)(eq - v) : 0;
            if (!eq || !eq[1]) {
                tool_error("--shape '%s': expected AU=MESH", v);
                return TOOL_EXIT_USAGE;
            }
            if (idlen >= FSP_AU_ID_MAX || !fsp_au_id_side(v, idlen)) {
                tool_error("--shape '%s': '%.*s' is not an AU identifier (a FACS number 1..%d, "
                           "optionally followed by L or R: 1, 12L, 20R)",
                           v, (int)idlen, v, FSP_AU_NUMBER_MAX);
                return TOOL_EXIT_USAGE;
            }
            if (o->nshapes >= LEARN_MAX_SHAPES) {
                tool_error("--shape: at most %d shapes", LEARN_MAX_SHAPES);
                return TOOL_EXIT_USAGE;
            }
            memcpy(o->id[o->nshapes], v, idlen);
            o->id[o->nshapes][idlen] = '\0';
            for (k = 0; k < o->nshapes; k++) {
                const char *p = o->id[k], *q = o->id[o->nshapes];
                size_t lp = strlen(p), lq = strlen(q);
                int bp = fsp_au_id_side(p, lp) != 'B', bq = fsp_au_id_side(q, lq) != 'B';
                /* the same AU twice, or a bilateral AU and one of its halves */
                if (!strcmp(p, q) || (bp != bq && lp - (size_t)bp == lq - (size_t)bq &&
                                      !strncmp(p, q, lp - (size_t)bp))) {
                    tool_error("--shape '%s': AU %s is already given by --shape %s=%s", v, q, p, o->path[k]);
                    return TOOL_EXIT_USAGE;
                }
            }
            o->path[o->nshapes++] = eq + 1;
        } else if (!strcmp(a, "--smooth")) {
            double x;
            if (!strcmp(argv[i + 1], "auto")) {
                o->smooth = FSP_FIT_SMOOTH_AUTO;
            } else if (tool_parse_real(argv[i + 1], &x) != 0 || !(x >= 0) || x > 1e6) {
                tool_error("--smooth: '%s' is not auto or a number in [0, 1e6]", argv[i + 1]);
                return TOOL_EXIT_USAGE;
            } else {
                o->smooth = x > 0 ? x : FSP_FIT_SMOOTH_NONE;
            }
            i++;
        } else if (!strcmp(a, "--sample")) {
            const char *v = argv[++i];
            if (!strcmp(v, "rays")) {
                o->sample = SAMPLE_RAYS;
            } else if (!strcmp(v, "topology")) {
                o->sample = SAMPLE_TOPOLOGY;
            } else {
                tool_error("--sample: '%s' is not rays or topology", v);
                return TOOL_EXIT_USAGE;
            }
        } else if (!strcmp(a, "--param")) {
            const char *v = argv[++i];
            if (!strcmp(v, "registered")) {
                o->registered = 1;
            } else if (!strcmp(v, "pinned")) {
                o->registered = 0;
            } else {
                tool_error("--param: '%s' is not pinned or registered", v);
                return TOOL_EXIT_USAGE;
            }
            o->param_given = 1;
        } else if (!strcmp(a, "--template")) {
            o->template_path = argv[++i];
        } else if (!strcmp(a, "--behind")) {
            double x;
            if (tool_parse_real(argv[i + 1], &x) != 0 || !(x > 0) || x > 100) {
                tool_error("--behind: '%s' is not a number of eye distances in (0, 100]", argv[i + 1]);
                return TOOL_EXIT_USAGE;
            }
            o->behind = x;
            o->behind_given = 1;
            i++;
        } else {
            tool_error("au learn: unknown option '%s'", a);
            return TOOL_EXIT_USAGE;
        }
    }
    if (!o->neutral || !o->out || !o->nshapes) {
        tool_error("au learn needs --neutral MESH, at least one --shape AU=MESH and -o TABLE.fau");
        return TOOL_EXIT_USAGE;
    }
    if (o->behind_given && o->sample != SAMPLE_RAYS) {
        /* a --behind meant for rays must not pass unused under the default */
        tool_error("--behind: applies to --sample rays only (the default is --sample topology, "
                   "which scans no second time and has no gaps)");
        return TOOL_EXIT_USAGE;
    }
    if (o->template_path && !o->registered) {
        tool_error("--template: applies to registered parameters only (the default; not --param pinned)");
        return TOOL_EXIT_USAGE;
    }
    if (!tool_is_mesh_path(o->neutral)) {
        tool_error("--neutral '%s': not a mesh file (.obj, .ply or .vtk, optionally .gz)", o->neutral);
        return TOOL_EXIT_USAGE;
    }
    return 0;
}

/* Fits `scan` with `params` and the smoothness `smooth` (fsp_fit_desc.smooth), no correction. */
static int fit_mask(fsp_mask *mask, const fsp_scan *scan, const fsp_params *params, fsp_real smooth,
                    const char *what)
{
    fsp_fit_desc desc;
    fsp_diag diag = { 0, 0, -1, "", "" };
    size_t size = fsp_fit_workspace_size(scan);
    void *work = malloc(size);
    fsp_result r;
    if (!work) {
        tool_error("out of memory");
        return -1;
    }
    memset(&desc, 0, sizeof desc);
    desc.smooth = smooth;
    fsp_mask_init(mask);
    fsp_mask_default_trims(mask);
    r = fsp_fit_grid(mask, scan, params, &desc, work, size, NULL, &diag);
    free(work);
    if (r != FSP_OK) {
        tool_report(what, r, &diag);
        if (r == FSP_E_TOO_FEW_POINTS && smooth == FSP_FIT_SMOOTH_AUTO)
            tool_error("%s: nothing written; --smooth LAMBDA (auto's is %g) insists, the smoothness "
                       "term then shaping what the data do not decide", what, FSP_FIT_SMOOTH_DEFAULT);
        return -1;
    }
    return 0;
}

/* Why samples of a shape are no data (reported per shape). */
typedef struct gap_count {
    int missed;  /* beside a sample the neutral's scan missed */
    int behind;  /* not seen by the neutral's scan: inside the mouth, in a crease */
} gap_count;

static fsp_real radius(const fsp_real p[3])
{
    return sqrt(p[0] * p[0] + p[2] * p[2]);
}

/* What the scanner interpolates for --sample rays, two values a vertex per pass: each
 * vertex's neutral position and its displacement (shape minus neutral), in the head frame,
 * into the texture coordinates of the shape `m`: x y of the position (pass 0), z of the
 * position and x of the displacement (pass 1), y z of the displacement (pass 2). The
 * displacement is interpolated, not taken as the hit minus the neutral point: the scanner
 * places a hit by the radius interpolated in angle and height, which is not the linear
 * point of the triangle the neutral point is; near the axis (a window's lower rows that
 * reach the end of the neck) the two differ by a large part of the radius, and skin that
 * does not move would be learned as motion. */
static void frame_values_as_texcoords(fsp_mesh *m, const fsp_mesh *from, const fsp_head_frame *f, int pass)
{
    int v, k;
    for (v = 0; v < m->nvertices; v++) {
        fsp_real p[3], d[3], q[3], e[3];
        for (k = 0; k < 3; k++) {
            p[k] = from->positions[v][k] - f->origin[k];
            d[k] = m->positions[v][k] - from->positions[v][k];
        }
        for (k = 0; k < 3; k++) {
            const fsp_real *ax = k == 0 ? f->x : k == 1 ? f->y : f->z;
            q[k] = p[0] * ax[0] + p[1] * ax[1] + p[2] * ax[2];
            e[k] = d[0] * ax[0] + d[1] * ax[1] + d[2] * ax[2];
        }
        m->texcoords[v][0] = pass == 0 ? q[0] : pass == 1 ? q[2] : e[1];
        m->texcoords[v][1] = pass == 0 ? q[1] : pass == 1 ? e[0] : e[2];
    }
    m->has_texcoords = 1;
}

/* The rays a shape is scanned on: the neutral's, continued beyond its window by a margin
 * at the same spacing, so that skin which an expression moves out of the window (the chin
 * of an opened jaw) is still seen and the border control points keep their data. */
typedef struct ray_grid {
    fsp_scan_window window;
    int rows, cols;
} ray_grid;

#define LEARN_MARGIN 0.25 /* of the window's rows and columns, on each side */

static void ray_grid_around(ray_grid *rg, const fsp_scan_window *w, int rows, int cols)
{
    int mr = (int)(LEARN_MARGIN * rows), mc = (int)(LEARN_MARGIN * cols);
    if (rows + 2 * mr > FSP_SCAN_MAX_ROWS)
        mr = (FSP_SCAN_MAX_ROWS - rows) / 2;
    if (cols + 2 * mc > FSP_SCAN_MAX_COLS)
        mc = (FSP_SCAN_MAX_COLS - cols) / 2;
    rg->rows = rows + 2 * mr;
    rg->cols = cols + 2 * mc;
    fsp_scan_window_from_grid(w, rows, cols, -mr, -mc, &rg->window.y_top, &rg->window.theta0);
    fsp_scan_window_from_grid(w, rows, cols, rows - 1 + mr, cols - 1 + mc, &rg->window.y_bottom,
                              &rg->window.theta1);
}

/* --sample rays: the shape `sm` is scanned on the rays `rg`, and each hit is a point of
 * some triangle of the shape at some barycentric coordinates: the same point of the
 * neutral `nm` is where that skin point was (the scanner interpolates the neutral's
 * vertex positions as texture coordinates). Its height and angle place it on the
 * neutral's grid, whose parameters there (bilinear) are the sample's, and the sample is
 * the vertices' displacement interpolated at the same point (frame_values_as_texcoords:
 * still skin gives exactly nothing). Skin from outside the neutral's window is
 * left out; a hit is a gap when its neutral point lies beside a sample the neutral's scan
 * missed, or when the neutral's scan did not see it — it lies more than `behind` (mesh
 * units) behind the neutral's surface there: teeth, tongue, the inside of the lips and the
 * mouth's socket, which a ray between opened lips meets, or skin folded into a crease.
 * `disp` and `dparams` get the samples (rg's grid: the hits that are data) and their
 * parameters; `shape`, `st` and `pn` are scratch of rg's size. */
static int rays_displacement(fsp_scan *disp, fsp_params *dparams, fsp_scan *shape, fsp_real (*st)[2],
                             fsp_real (*pn)[3], gap_count *gaps, const fsp_scan *neutral,
                             const fsp_params *params, const fsp_mesh *nm, fsp_mesh *sm, const tool_import_info *info,
                             const ray_grid *rg, fsp_real behind, const char *path)
{
    const fsp_scan_window *w = &info->window;
    fsp_diag diag = { 0, 0, -1, "", "" };
    int pass, i, k, rows = neutral->rows, cols = neutral->cols, n = rg->rows * rg->cols;
    for (pass = 0; pass < 3; pass++) {
        fsp_result r;
        frame_values_as_texcoords(sm, nm, &info->frame, pass);
        r = fsp_scanner_scan(shape, st, sm, &info->frame, &rg->window, rg->rows, rg->cols, &diag);
        sm->has_texcoords = 0;
        if (r != FSP_OK) {
            tool_report(path, r, &diag);
            return -1;
        }
        for (i = 0; i < n; i++) {
            if (pass == 0) {
                pn[i][0] = st[i][0];
                pn[i][1] = st[i][1];
            } else if (pass == 1) {
                pn[i][2] = st[i][0];
                disp->xyz[i][0] = st[i][1];
            } else {
                disp->xyz[i][1] = st[i][0];
                disp->xyz[i][2] = st[i][1];
            }
        }
    }
    memset(gaps, 0, sizeof *gaps);
    disp->rows = dparams->rows = rg->rows;
    disp->cols = dparams->cols = rg->cols;
    dparams->kind = params->kind;
    dparams->separable = 0;
    for (i = 0; i < n; i++) {
        fsp_real row, col, fr, fc, rmin = HUGE_VAL, uw[2] = { 0, 0 };
        int g, h, a, b, seen = 1;
        disp->valid[i] = 0;
        /* a sample left out still has its parameter read (the fit checks every one) */
        dparams->uw[i][0] = dparams->uw[i][1] = 0;
        if (!shape->valid[i])
            continue;
        fsp_scan_window_to_grid(w, rows, cols, pn[i][1], atan2(pn[i][0], pn[i][2]), &row, &col);
        if (!(row >= 0 && row <= rows - 1 && col >= 0 && col <= cols - 1))
            continue; /* skin from outside the neutral's window */
        g = (int)row < rows - 2 ? (int)row : rows - 2;
        h = (int)col < cols - 2 ? (int)col : cols - 2;
        fr = row - g;
        fc = col - h;
        for (a = 0; a < 2; a++)
            for (b = 0; b < 2; b++) {
                int j = (g + a) * cols + h + b;
                fsp_real wt = (a ? fr : 1 - fr) * (b ? fc : 1 - fc);
                if (!neutral->valid[j]) {
                    seen = 0;
                    continue;
                }
                rmin = fmin(rmin, radius(neutral->xyz[j]));
                for (k = 0; k < 2; k++)
                    uw[k] += wt * params->uw[j][k];
            }
        if (!seen) {
            gaps->missed++;
        } else if (radius(pn[i]) < rmin - behind) {
            gaps->behind++;
        } else {
            disp->valid[i] = 1;
            dparams->uw[i][0] = uw[0];
            dparams->uw[i][1] = uw[1];
        }
    }
    return 0;
}

/* --sample topology: `disp` gets the shape's vertex displacements (in the head frame)
 * interpolated at each of the neutral's samples by the scanner, as it interpolates texture
 * coordinates: x y, then z. `st` holds a grid of pairs; nm->texcoords nvertices pairs;
 * `tmp` is scratch. */
static int topology_displacement(fsp_scan *disp, fsp_scan *tmp, fsp_real (*st)[2], const fsp_scan *neutral,
                                 fsp_mesh *nm, const fsp_mesh *sm, const tool_import_info *info,
                                 const char *path)
{
    const fsp_head_frame *f = &info->frame;
    fsp_diag diag = { 0, 0, -1, "", "" };
    int pass, v, i, n = neutral->rows * neutral->cols;
    nm->has_texcoords = 1;
    for (pass = 0; pass < 2; pass++) {
        fsp_result r;
        for (v = 0; v < nm->nvertices; v++) {
            fsp_real d[3];
            for (i = 0; i < 3; i++)
                d[i] = sm->positions[v][i] - nm->positions[v][i];
            if (pass) {
                nm->texcoords[v][0] = d[0] * f->z[0] + d[1] * f->z[1] + d[2] * f->z[2];
                nm->texcoords[v][1] = 0;
            } else {
                nm->texcoords[v][0] = d[0] * f->x[0] + d[1] * f->x[1] + d[2] * f->x[2];
                nm->texcoords[v][1] = d[0] * f->y[0] + d[1] * f->y[1] + d[2] * f->y[2];
            }
        }
        r = fsp_scanner_scan(tmp, st, nm, f, &info->window, neutral->rows, neutral->cols, &diag);
        if (r != FSP_OK) {
            tool_report(path, r, &diag);
            return -1;
        }
        for (i = 0; i < n; i++) {
            if (!neutral->valid[i])
                continue;
            if (pass) {
                disp->xyz[i][2] = st[i][0];
            } else {
                disp->xyz[i][0] = st[i][0];
                disp->xyz[i][1] = st[i][1];
            }
        }
    }
    nm->has_texcoords = 0;
    return 0;
}

typedef struct cp_mag {
    int row, col;
    fsp_real mag;
} cp_mag;

static int by_magnitude(const void *a, const void *b)
{
    fsp_real x = ((const cp_mag *)a)->mag, y = ((const cp_mag *)b)->mag;
    return x > y ? -1 : x < y;
}

/* The AU `id` from the control-point displacements d (frame units). */
static void make_au(fsp_au *au, const char *id, fsp_real d[FSP_MASK_ROWS][FSP_MASK_COLS][3],
                    const fsp_au_table *names)
{
    static cp_mag order[FSP_MASK_CPS];
    int side = fsp_au_id_side(id, strlen(id)), r, c, n = 0, k, known = fsp_au_find(names, id);
    fsp_real mx = 0;
    if (known < 0) {
        /* the name of the bilateral AU for a half, or of a half for the bilateral AU */
        char other[FSP_AU_ID_MAX + 1];
        size_t len = strlen(id);
        if (side == 'B')
            snprintf(other, sizeof other, "%sL", id);
        else
            snprintf(other, sizeof other, "%.*s", (int)(len - 1), id);
        known = fsp_au_find(names, other);
    }
    memset(au, 0, sizeof *au);
    snprintf(au->id, sizeof au->id, "%s", id);
    snprintf(au->name, sizeof au->name, "%s", known >= 0 ? names->au[known].name : "learned");
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++) {
            if ((side == 'L' && c < FSP_MASK_COLS / 2) || (side == 'R' && c >= FSP_MASK_COLS / 2))
                continue;
            order[n].row = r;
            order[n].col = c;
            order[n].mag = sqrt(d[r][c][0] * d[r][c][0] + d[r][c][1] * d[r][c][1] + d[r][c][2] * d[r][c][2]);
            if (order[n].mag > mx)
                mx = order[n].mag;
            n++;
        }
    qsort(order, (size_t)n, sizeof order[0], by_magnitude);
    for (k = 0; k < n && k < FSP_AU_CP_MAX; k++) {
        fsp_au_cp *cp;
        if (!(order[k].mag >= LEARN_KEEP_FRACTION * mx) || !(order[k].mag > 0))
            break;
        cp = &au->cp[au->ncp++];
        cp->row = order[k].row;
        cp->col = order[k].col;
        memcpy(cp->d, d[cp->row][cp->col], sizeof cp->d);
    }
}

/* The surface displacement net of the AU `au` (frame units, the control points make_au
 * kept) in the head frame: the net whose surface is the AU's displacement field. */
static void au_net(fsp_mask *net, const fsp_au *au, const fsp_frame *frame)
{
    int i;
    fsp_mask_init(net);
    for (i = 0; i < au->ncp; i++)
        fsp_frame_vector_to_world(frame, au->cp[i].d, net->cp[au->cp[i].row][au->cp[i].col]);
}

/* How faithfully the displacement net `net` (au_net) reproduces the motion it was learned
 * from: the rms over the valid samples of `disp` of its surface displacement at each
 * sample's parameters minus the sample's own displacement (the shape's skin motion
 * there), relative to the rms of the latter; 0 is the shape's motion exactly, 1 no motion
 * at all. */
static fsp_real au_residual(const fsp_mask *net, const fsp_scan *disp, const fsp_params *params)
{
    fsp_real num = 0, den = 0, p[FSP_MASK_DIM];
    int i, k, n = disp->rows * disp->cols;
    for (i = 0; i < n; i++) {
        if (!disp->valid[i])
            continue;
        fsp_mask_eval(net, params->uw[i][0], params->uw[i][1], p, NULL, NULL);
        for (k = 0; k < 3; k++) {
            num += (p[k] - disp->xyz[i][k]) * (p[k] - disp->xyz[i][k]);
            den += disp->xyz[i][k] * disp->xyz[i][k];
        }
    }
    return den > 0 ? sqrt(num / den) : 1;
}

/* The diagonal of the mesh's bounding box: the head's size for the bounds above. */
static fsp_real mesh_size(const fsp_mesh *m)
{
    fsp_real lo[3], hi[3], d = 0;
    int v, k;
    for (k = 0; k < 3; k++)
        lo[k] = hi[k] = m->nvertices ? m->positions[0][k] : 0;
    for (v = 1; v < m->nvertices; v++)
        for (k = 0; k < 3; k++) {
            lo[k] = fmin(lo[k], m->positions[v][k]);
            hi[k] = fmax(hi[k], m->positions[v][k]);
        }
    for (k = 0; k < 3; k++)
        d += (hi[k] - lo[k]) * (hi[k] - lo[k]);
    return sqrt(d);
}

/* Checks that the shape `sm` (path) is a blend shape of the neutral `nm` (npath): the same
 * vertices and faces, some vertex moved, none beyond LEARN_MAX_MOVE * size. 0, or -1
 * after a message naming the shape. */
static int check_shape(const fsp_mesh *sm, const fsp_mesh *nm, fsp_real size, const char *path,
                       const char *npath)
{
    fsp_real most = 0;
    int v, t, k, far = -1;
    if (sm->nvertices != nm->nvertices) {
        tool_error("%s: %d vertices, the neutral %s has %d (a blend shape moves the neutral's vertices)",
                   path, sm->nvertices, npath, nm->nvertices);
        return -1;
    }
    if (sm->ntriangles != nm->ntriangles) {
        tool_error("%s: %d triangles, the neutral %s has %d (a blend shape keeps the neutral's faces)",
                   path, sm->ntriangles, npath, nm->ntriangles);
        return -1;
    }
    for (t = 0; t < nm->ntriangles; t++)
        if (memcmp(sm->triangles[t], nm->triangles[t], sizeof nm->triangles[t]) != 0) {
            tool_error("%s: triangle %d joins vertices %u %u %u, the neutral's %u %u %u (a blend "
                       "shape keeps the neutral's faces and vertex numbers)",
                       path, t, sm->triangles[t][0], sm->triangles[t][1], sm->triangles[t][2],
                       nm->triangles[t][0], nm->triangles[t][1], nm->triangles[t][2]);
            return -1;
        }
    for (v = 0; v < nm->nvertices; v++) {
        fsp_real d = 0;
        for (k = 0; k < 3; k++)
            d += (sm->positions[v][k] - nm->positions[v][k]) * (sm->positions[v][k] - nm->positions[v][k]);
        d = sqrt(d);
        if (!(d <= most)) {
            most = d;
            far = v;
        }
    }
    if (far < 0 || most == 0) {
        tool_error("%s: moves no vertex of the neutral %s: a shape equal to the neutral is no AU", path,
                   npath);
        return -1;
    }
    if (!(most <= LEARN_MAX_MOVE * size)) {
        tool_error("%s: vertex %d moves %.4g, more than %g of the head's size %.4g (the diagonal of "
                   "the neutral's bounding box): a stray vertex, or a shape of another mesh",
                   path, far, most, LEARN_MAX_MOVE, size);
        return -1;
    }
    return 0;
}

/* 1 when every AU an expression of `from` uses exists in `t` (directly or by halves). */
static int expr_resolves(const fsp_expr *e, const fsp_au_table *t)
{
    int k;
    for (k = 0; k < e->nuse; k++) {
        fsp_au_weights w;
        fsp_au_weights_clear(&w);
        if (fsp_au_weights_add(&w, t, e->use[k].id, 1.0) != FSP_OK)
            return 0;
    }
    return 1;
}

static fsp_result write_table(const void *o, fsp_sink_fn s, void *u)
{
    return fsp_au_table_write(o, s, u);
}

int cmd_au_learn(int argc, char **argv)
{
    fsp_scan *neutral = NULL, *shape = NULL, *disp = NULL;
    fsp_params *params = NULL, *dparams = NULL;
    static fsp_mask mask_neutral, fit_d;
    static fsp_au_table table, defaults, check;
    static fsp_real d[FSP_MASK_ROWS][FSP_MASK_COLS][3];
    learn_opts o;
    tool_import_info info;
    fsp_mesh nm, sm;
    fsp_landmarks lm;
    fsp_frame frame;
    fsp_register_report reg;
    char note[256] = "";
    fsp_diag diag = { 0, 0, -1, "", "" };
    fsp_result r;
    fsp_real(*st)[2] = NULL, (*pn)[3] = NULL, size;
    tool_membuf text = { NULL, 0, 0 };
    ray_grid rg;
    tool_progress prog;
    int parsed = parse_args(&o, argc, argv), k, i, rows, cols, rc = TOOL_EXIT_FAIL;
    if (parsed >= 100)
        return parsed - 100;
    if (parsed)
        return usage(stderr);
    {
        /* every file, before the neutral is imported */
        const char *outs[1], *ins[LEARN_MAX_SHAPES + 2];
        outs[0] = o.out;
        ins[0] = o.neutral;
        ins[1] = o.landmarks;
        for (k = 0; k < o.nshapes; k++)
            ins[k + 2] = o.path[k];
        if ((k = tool_check_files(outs, 1, ins, o.nshapes + 2)) != 0)
            return k;
    }
    /* A stage bar: the neutral's import and fit, then one step a shape. */
    tool_progress_begin(&prog, TOOL_IMPORT_STAGES + 1 + o.nshapes, o.import.quiet);
    o.import.progress = &prog;
    memset(&sm, 0, sizeof sm);
    memset(&nm, 0, sizeof nm);
    if (fsp_au_table_default(&defaults) != FSP_OK)
        return TOOL_EXIT_FAIL;
    if (!(neutral = tool_import(o.neutral, &o.import, &info)))
        goto done;
    rows = neutral->rows;
    cols = neutral->cols;
    ray_grid_around(&rg, &info.window, rows, cols);
    if (!(shape = tool_scan_new(rg.rows, rg.cols)) || !(disp = tool_scan_new(rg.rows, rg.cols)) ||
        !(params = tool_params_new(rows, cols)) || !(dparams = tool_params_new(rg.rows, rg.cols)))
        goto done;
    if (o.landmarks) {
        if (tool_load_landmarks(&lm, o.landmarks) != 0)
            goto done;
        r = fsp_landmarks_check(&lm, rows, cols, &diag);
        if (r != FSP_OK) {
            tool_report(o.landmarks, r, &diag);
            goto done;
        }
    } else if (tool_detect_landmarks(&lm, neutral, o.neutral, tool_import_hint(&o.import, 1)) != 0) {
        goto done;
    }
    if (o.registered) {
        /* asked for, a refusal is an error; by default, the neutral is pinned instead */
        int rst = tool_param_registered(params, neutral, &lm, o.template_path, NULL, &reg, o.neutral,
                                        o.param_given ? NULL : note, sizeof note);
        if (rst < 0)
            goto done;
        o.registered = rst == 0;
    }
    if (!o.registered) {
        r = fsp_param_pinned(params, neutral, &lm, &diag);
        if (r != FSP_OK) {
            tool_report(o.landmarks ? o.landmarks : o.neutral, r, &diag);
            goto done;
        }
    }
    if (fit_mask(&mask_neutral, neutral, params, LEARN_NEUTRAL_SMOOTH, o.neutral) != 0)
        goto done;
    tool_progress_step(&prog, TOOL_IMPORT_STAGES + 1, "au learn: neutral    ");
    if (fsp_facs_frame(&frame, &mask_neutral) != FSP_OK) {
        tool_error("%s: the fitted mask's characteristic points span no face frame", o.neutral);
        goto done;
    }
    /* the neutral's vertices: where each skin point of a shape was */
    if (tool_load_mesh(&nm, o.neutral) != 0)
        goto done;
    size = mesh_size(&nm);
    st = malloc(sizeof *st * (size_t)rg.rows * (size_t)rg.cols);
    pn = malloc(sizeof *pn * (size_t)rg.rows * (size_t)rg.cols);
    if (!st || !pn) {
        tool_error("out of memory");
        goto done;
    }
    if (fsp_scan_copy(disp, neutral) != FSP_OK) {
        tool_error("out of memory");
        goto done;
    }
    memset(&table, 0, sizeof table);
    tool_progress_clear(&prog);
    printf("%s: %d x %d face window, %d valid samples, eye distance %.4g, %s sampling\n", tool_esc(o.neutral), rows,
           cols, fsp_scan_count_valid(neutral), frame.unit,
           o.sample == SAMPLE_RAYS ? "rays" : "topology");
    if (o.registered)
        printf("%s: parameters registered to %s: feature cost %.4f -> %.4f, correction largest %.3f, rms %.3f "
               "knot spans\n", tool_esc(o.neutral), tool_esc(o.template_path ? o.template_path : tool_template_builtin),
               reg.cost_before, reg.cost_after, reg.max_shift, reg.rms_shift);
    else if (note[0])
        printf("%s: parameters pinned: %s\n", tool_esc(o.neutral), note);
    fflush(stdout);
    for (k = 0; k < o.nshapes; k++) {
        fsp_real mx = 0, resid, fresid;
        gap_count gaps = { 0, 0 };
        int r0, c0;
        if (tool_load_mesh(&sm, o.path[k]) != 0 || check_shape(&sm, &nm, size, o.path[k], o.neutral) != 0)
            goto done;
        if (o.sample == SAMPLE_TOPOLOGY
                ? topology_displacement(disp, shape, st, neutral, &nm, &sm, &info, o.path[k])
                : rays_displacement(disp, dparams, shape, st, pn, &gaps, neutral, params, &nm, &sm, &info, &rg, o.behind * frame.unit, o.path[k]))
            goto done;
        tool_free_mesh(&sm);
        if (fit_mask(&fit_d, disp, o.sample == SAMPLE_TOPOLOGY ? params : dparams, o.smooth, o.path[k]) != 0)
            goto done;
        for (r0 = 0; r0 < FSP_MASK_ROWS; r0++)
            for (c0 = 0; c0 < FSP_MASK_COLS; c0++)
                fsp_frame_vector_to_local(&frame, fit_d.cp[r0][c0], d[r0][c0]);
        make_au(&table.au[table.nau], o.id[k], d, &defaults);
        for (i = 0; i < table.au[table.nau].ncp; i++) {
            const fsp_real *v = table.au[table.nau].cp[i].d;
            fsp_real m = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            mx = m > mx ? m : mx;
        }
        if (!(mx >= LEARN_MIN_AU)) {
            tool_error("%s: moves nothing the neutral's face window sees (the AU's largest control-point "
                       "displacement is %.3g eye distances)", o.path[k], mx);
            goto done;
        }
        if (!(mx <= FSP_AU_MAX_DISPLACEMENT)) {
            tool_error("%s: the AU moves a control point by %.4g eye distances, more than the %d an AU "
                       "table takes", o.path[k], mx, FSP_AU_MAX_DISPLACEMENT);
            goto done;
        }
        /* the fit's own residual (what the smoothness costs), then the AU's (the cut too) */
        fresid = au_residual(&fit_d, disp, o.sample == SAMPLE_TOPOLOGY ? params : dparams);
        au_net(&fit_d, &table.au[table.nau], &frame);
        resid = au_residual(&fit_d, disp, o.sample == SAMPLE_TOPOLOGY ? params : dparams);
        tool_progress_clear(&prog);
        printf("AU %-4s %-22s %3d control points, largest %.4f units, residual %.3f (fit %.3f), from %s",
               o.id[k], table.au[table.nau].name, table.au[table.nau].ncp, mx, resid, fresid,
               tool_esc(o.path[k]));
        if (o.sample == SAMPLE_RAYS)
            printf(" (gaps: %d beside a missed sample, %d not seen by the neutral's scan)", gaps.missed, gaps.behind);
        printf("\n");
        fflush(stdout);
        table.nau++;
        tool_progress_step(&prog, TOOL_IMPORT_STAGES + 2 + k, "au learn: shapes     ");
    }
    for (k = 0; k < defaults.nexpr; k++)
        if (expr_resolves(&defaults.expr[k], &table))
            table.expr[table.nexpr++] = defaults.expr[k];
    /* The table must read back (sides, duplicates, sizes): check before writing it. */
    if (fsp_au_table_write(&table, tool_membuf_sink, &text) != FSP_OK) {
        tool_error("out of memory");
        goto done;
    }
    r = fsp_au_table_read(&check, text.data, text.len, &diag);
    if (r != FSP_OK) {
        tool_error("%s: the learned table does not read back: %s: %s (%s)", o.out, diag.field,
                   diag.message, fsp_result_string(r));
        goto done;
    }
    if (tool_save(o.out, write_table, &table) != 0)
        goto done;
    rc = TOOL_EXIT_OK;
done:
    tool_progress_end(&prog);
    tool_membuf_free(&text);
    free(st);
    free(pn);
    free(dparams);
    free(neutral);
    free(shape);
    free(disp);
    free(params);
    tool_free_mesh(&sm);
    tool_free_mesh(&nm);
    return rc;
}
