/* bench/enginebench.c — what a game engine pays per frame for a face: AU weights from a
 * sequence, the posed mask, its interleaved vertex buffer.
 *
 * Cases, each timed frame by frame (the sequence's frame f mod its length drives the
 * weights) and reported as the median in nanoseconds per frame:
 *   copy             memcpy of one frame's output bytes (the vertex buffer): the floor
 *   pose             fsp_seq_sample and fsp_facs_pose
 *   tessellate       fsp_tess_run into the interleaved buffer (a fixed posed mask)
 *   pose_tessellate  both, what an engine does every frame
 *   pose_tessellate_refined  the same for the mask with its refinement overlays (mouth
 *                    and eyes at two levels, fitted to the same samples: 320 control
 *                    points; with --mask FILE the file's overlays, and the other cases
 *                    take its base without them)
 * The mask is the built-in synthetic face fitted with pinned parameters (or --mask FILE),
 * the AU table the built-in one, the grid the default 61 x 79. The targets, measured in
 * the same run: pose_tessellate <= 20 x copy, pose_tessellate_refined <= 1.5 x
 * pose_tessellate. --case NAME runs that case alone (the others' rows and the ratios
 * they take part in are left out), for instruction counts under callgrind:
 *   valgrind --tool=callgrind --toggle-collect=fsp_seq_sample --toggle-collect=fsp_facs_pose
 *            --toggle-collect=fsp_tess_run build/enginebench --frames 100 --case NAME */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "files.h"
#include "tool.h"

enum { CASE_COPY, CASE_POSE, CASE_TESS, CASE_BOTH, CASE_REFINED, CASES };
static const char *const case_names[CASES] = { "copy", "pose", "tessellate", "pose_tessellate",
                                               "pose_tessellate_refined" };

/* The built-in synthetic face (tool_synth_mask), and the same refined (mouth and eyes,
 * two levels): `base` without the overlays, `refined` with them. */
static int synth_masks(fsp_mask *base, fsp_mask *refined)
{
    fsp_refine_desc rd;
    memset(&rd, 0, sizeof rd);
    rd.regions = FSP_REFINE_MOUTH | FSP_REFINE_EYES;
    rd.levels = 2;
    return tool_synth_mask_refined(base, refined, &rd);
}

/* Four seconds at 25 fps through the emotions of the built-in table and single AUs. */
static const char sequence[] = "facespline-seq 1\n"
                               "fps 25\n"
                               "key 0 neutral\n"
                               "key 0.5 happiness smooth\n"
                               "key 1.25 au 12L=1,45=0.5\n"
                               "key 2 surprise smooth\n"
                               "key 2.75 anger\n"
                               "key 3.5 sadness smooth\n"
                               "key 4 neutral\n";

static int usage(FILE *f)
{
    fprintf(f, "usage: enginebench [--csv] [--frames N] [--mask MASK.fsm] [--case NAME]\n");
    return f == stdout ? TOOL_EXIT_OK : TOOL_EXIT_USAGE;
}

int main(int argc, char **argv)
{
    static fsp_mask neutral, posed, refined, posed_refined;
    static fsp_au_table table;
    static fsp_seq seq;
    const char *mask_path = NULL;
    int frames = 5000, csv = 0, only = -1, i, c, f, nu, nw, nv, nframes;
    size_t plan_size, vbytes;
    void *plan_mem;
    fsp_tess_plan *plan;
    fsp_tess_buffers out;
    fsp_au_weights w;
    fsp_diag diag;
    fsp_result r;
    float *vertices, *copy;
    double *t[CASES], med[CASES], sink = 0;
    tool_name = "enginebench";
    for (i = 1; i < argc; i++) {
        long n;
        const char *a = argv[i], *val = i + 1 < argc ? argv[i + 1] : "";
        if (!strcmp(a, "--csv")) {
            csv = 1;
        } else if (!strcmp(a, "--frames") && !tool_parse_int(val, 1, 10000000, &n)) {
            frames = (int)n;
            i++;
        } else if (!strcmp(a, "--mask") && *val) {
            mask_path = val;
            i++;
        } else if (!strcmp(a, "--case") && *val) {
            for (c = 0; c < CASES && strcmp(val, case_names[c]); c++)
                ;
            if (c == CASES) {
                tool_error("unknown case '%s'", val);
                return usage(stderr);
            }
            only = c;
            i++;
        } else if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            return usage(stdout);
        } else {
            tool_error("bad option '%s'", a);
            return usage(stderr);
        }
    }
    if (mask_path) {
        if (tool_load_mask(&refined, mask_path) != 0)
            return TOOL_EXIT_FAIL;
        neutral = refined;
        fsp_refine_clear(&neutral);
    } else if (synth_masks(&neutral, &refined) != 0) {
        return TOOL_EXIT_FAIL;
    }
    if ((r = fsp_au_table_default(&table)) != FSP_OK ||
        (r = fsp_seq_read(&seq, sequence, sizeof sequence - 1, &table, &diag)) != FSP_OK) {
        tool_report("built-in sequence", r, &diag);
        return TOOL_EXIT_FAIL;
    }
    nframes = fsp_seq_frame_count(&seq);

    plan_size = fsp_tess_plan_size(0, 0);
    plan_mem = malloc(plan_size);
    if (!plan_mem || fsp_tess_plan_init(&plan, 0, 0, plan_mem, plan_size) != FSP_OK) {
        tool_error("out of memory");
        return TOOL_EXIT_FAIL;
    }
    fsp_tess_plan_grid(plan, &nu, &nw);
    nv = nu * nw;
    vbytes = (size_t)nv * FSP_TESS_VERTEX_FLOATS * sizeof(float);
    vertices = malloc(vbytes);
    copy = malloc(vbytes);
    for (c = 0; c < CASES; c++)
        t[c] = malloc((size_t)frames * sizeof(double));
    if (!vertices || !copy || !t[0] || !t[1] || !t[2] || !t[3] || !t[4]) {
        tool_error("out of memory");
        return TOOL_EXIT_FAIL;
    }
    memset(&out, 0, sizeof out);
    out.vertices = vertices;
    posed = neutral;
    if (fsp_tess_run(plan, &posed, &out) != FSP_OK) { /* warm-up; also fills vertices */
        tool_error("the mask has a non-finite control point");
        return TOOL_EXIT_FAIL;
    }

    /* The cases take turns frame by frame, so a slow stretch of the shared machine hits
     * them all alike. */
    for (f = 0; f < frames; f++) {
        double t0, t1;
        int fr = f % nframes;
        if (only < 0 || only == CASE_COPY) {
            t0 = tool_now();
            memcpy(copy, vertices, vbytes);
            t1 = tool_now();
            t[CASE_COPY][f] = t1 - t0;
            sink += copy[(size_t)f % ((size_t)nv * FSP_TESS_VERTEX_FLOATS)];
        }

        if (only < 0 || only == CASE_POSE) {
            t0 = tool_now();
            fsp_seq_sample(&w, &seq, fr);
            r = fsp_facs_pose(&posed, &neutral, &table, &w);
            t1 = tool_now();
            t[CASE_POSE][f] = t1 - t0;
            if (r != FSP_OK) {
                tool_error("pose failed: %s", fsp_result_string(r));
                return TOOL_EXIT_FAIL;
            }
        }

        if (only < 0 || only == CASE_TESS) {
            t0 = tool_now();
            r = fsp_tess_run(plan, &posed, &out);
            t1 = tool_now();
            t[CASE_TESS][f] = t1 - t0;
            sink += vertices[(size_t)f % ((size_t)nv * FSP_TESS_VERTEX_FLOATS)];
        }

        if (only < 0 || only == CASE_BOTH) {
            t0 = tool_now();
            fsp_seq_sample(&w, &seq, (fr + 1) % nframes);
            r = fsp_facs_pose(&posed, &neutral, &table, &w);
            if (r == FSP_OK)
                r = fsp_tess_run(plan, &posed, &out);
            t1 = tool_now();
            t[CASE_BOTH][f] = t1 - t0;
            if (r != FSP_OK) {
                tool_error("pose or tessellation failed: %s", fsp_result_string(r));
                return TOOL_EXIT_FAIL;
            }
            sink += vertices[(size_t)(f + 1) % ((size_t)nv * FSP_TESS_VERTEX_FLOATS)];
        }

        if (only < 0 || only == CASE_REFINED) {
            t0 = tool_now();
            fsp_seq_sample(&w, &seq, (fr + 1) % nframes);
            r = fsp_facs_pose(&posed_refined, &refined, &table, &w);
            if (r == FSP_OK)
                r = fsp_tess_run(plan, &posed_refined, &out);
            t1 = tool_now();
            t[CASE_REFINED][f] = t1 - t0;
            if (r != FSP_OK) {
                tool_error("pose or tessellation of the refined mask failed: %s", fsp_result_string(r));
                return TOOL_EXIT_FAIL;
            }
            sink += vertices[(size_t)(f + 2) % ((size_t)nv * FSP_TESS_VERTEX_FLOATS)];
        }
    }
    for (c = 0; c < CASES; c++)
        med[c] = only < 0 || only == c ? tool_median(t[c], frames) : 0;

    if (csv) {
        printf("case,vertices,ns_per_frame\n");
        for (c = 0; c < CASES; c++)
            if (only < 0 || only == c)
                printf("%s,%d,%.0f\n", case_names[c], nv, 1e9 * med[c]);
    } else {
        printf("%-24s %8s %14s\n", "case", "vertices", "ns_per_frame");
        for (c = 0; c < CASES; c++)
            if (only < 0 || only == c)
                printf("%-24s %8d %14.0f\n", case_names[c], nv, 1e9 * med[c]);
    }
    printf("# median of %d frames, %d x %d grid, %zu bytes a frame%s", frames, nu, nw, vbytes,
           sink == 12345.678 ? " " : "");
    if (only < 0)
        printf("; pose_tessellate / copy = %.1f (target <= 20)\n"
               "# pose_tessellate_refined / pose_tessellate = %.2f (target <= 1.5), %d overlay control points\n",
               med[CASE_BOTH] / med[CASE_COPY], med[CASE_REFINED] / med[CASE_BOTH],
               fsp_refine_cp_count(&refined));
    else
        printf("\n");
    for (c = 0; c < CASES; c++)
        free(t[c]);
    free(vertices);
    free(copy);
    free(plan_mem);
    return TOOL_EXIT_OK;
}
