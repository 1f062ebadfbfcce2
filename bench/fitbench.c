/* bench/fitbench.c — times the least-squares fit of the 13 x 16 mask.
 *
 * Default: the built-in synthetic face on a 200 x 200 grid, x y z s t, one CSV row per
 * case (separable and general without the smoothness term, with auto smoothing (the
 * library's default, which on this complete grid is none) and with λ =
 * FSP_FIT_SMOOTH_DEFAULT, general with 10 % missing, chord, pinned, pinned with one and
 * three correction rounds; auto unless named) and three derived
 * rows (the first correction round with its coarse stage, a later round, the mean round
 * of three), each the median of repeated runs, the cases interleaved. Every repeat takes
 * both the thread's CPU time and the elapsed time: `median_ms`, `min_ms`, `p90_ms` and
 * `ratio` (each case's median over the separable case's, in the same run) are by the
 * clock --clock names (cpu, the default, or wall), `wall_median_ms` and `wall_ratio` by
 * elapsed time always.
 * With --grid FILE it times one case on that grid (what bench/compare_scipy.py uses),
 * with --smooth auto (the default), none or a λ, and can write the fitted mask with
 * --mask-out. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "files.h"
#include "tool.h"

/* Heap grids and parameters, reachable until exit. */
static fsp_scan *scan, *holed;
static fsp_params *params, *chord, *pinned;
static fsp_mask mask;

#define NONE FSP_FIT_SMOOTH_NONE

typedef struct result {
    const char *name, *param, *path;
    int points, repeats;
    double median_ms, min_ms, p90_ms, rms, wall_median_ms;
} result;

/* The clock: the thread's CPU time by default, so that time the shared machine gives to
 * other jobs (preemption) is not counted; --clock wall for elapsed time. */
static int wall_clock;

static double cpu_now(void)
{
    struct timespec ts;
    if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0)
        return tool_now();
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double bench_now(void)
{
    return wall_clock ? tool_now() : cpu_now();
}

static double median_of(double *t, int n)
{
    qsort(t, (size_t)n, sizeof *t, tool_cmp_double);
    return n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]);
}

/* Times `repeats` fits (after one warm-up) and fills r; returns 0 on success. */
static int time_case(result *r, const fsp_scan *s, const fsp_params *p, fsp_fit_path path,
                     fsp_real smooth, int corrections, int repeats, const char *mask_out)
{
    fsp_fit_desc desc;
    fsp_fit_report rep;
    fsp_diag diag = { 0, 0, -1, "", "" };
    size_t size = fsp_fit_workspace_size(s);
    void *work = malloc(size);
    double *t = malloc(sizeof *t * (size_t)repeats), *tw = malloc(sizeof *tw * (size_t)repeats);
    int k;
    fsp_result res;
    if (!work || !t || !tw) {
        tool_error("out of memory");
        return -1;
    }
    memset(&desc, 0, sizeof desc);
    desc.path = path;
    desc.corrections = corrections;
    desc.smooth = smooth;
    res = fsp_fit_grid(&mask, s, p, &desc, work, size, &rep, &diag); /* warm-up, with errors */
    if (res != FSP_OK) {
        tool_report(r->name, res, &diag);
        free(work);
        free(t);
        return -1;
    }
    r->rms = rep.errors.rms;
    r->points = rep.points;
    r->path = rep.path == FSP_FIT_SEPARABLE ? "separable" : "general";
    desc.skip_errors = 1;
    for (k = 0; k < repeats; k++) {
        double t0 = bench_now(), w0 = tool_now();
        fsp_fit_grid(&mask, s, p, &desc, work, size, NULL, NULL);
        t[k] = 1e3 * (bench_now() - t0);
        tw[k] = 1e3 * (tool_now() - w0);
    }
    r->repeats = repeats;
    r->median_ms = median_of(t, repeats);
    r->min_ms = t[0];
    r->p90_ms = t[(int)(0.9 * (repeats - 1))];
    r->wall_median_ms = median_of(tw, repeats);
    free(work);
    free(t);
    free(tw);
    if (mask_out && tool_save_mask(&mask, mask_out) != 0)
        return -1;
    return 0;
}

static void print_row(FILE *f, const result *r, double ref, double wall_ref)
{
    fprintf(f, "%s,%s,%s,%d,%d,%d,%d,%.4f,%.4f,%.4f,%.2f,%.6g,%.4f,%.2f\n", r->name, r->param,
            r->path, scan->rows, scan->cols, r->points, r->repeats, r->median_ms, r->min_ms,
            r->p90_ms, ref > 0 ? r->median_ms / ref : 1.0, r->rms, r->wall_median_ms,
            wall_ref > 0 ? r->wall_median_ms / wall_ref : 1.0);
}

static const char header[] = "case,param,path,rows,cols,points,repeats,median_ms,min_ms,p90_ms,"
                             "ratio,rms,wall_median_ms,wall_ratio\n";

static int write_svg(const char *path, const result *rs, int n)
{
    tool_out o;
    double mx = 0;
    int i, w = 640, bar = 28, h = 60 + n * (bar + 10);
    for (i = 0; i < n; i++)
        if (rs[i].median_ms > mx)
            mx = rs[i].median_ms;
    if (tool_out_open(&o, path) != 0)
        return -1;
    fprintf(o.f, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" "
                 "font-family=\"sans-serif\" font-size=\"12\">\n", w, h);
    fprintf(o.f, "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n"
                 "<text x=\"10\" y=\"20\" font-size=\"14\">fitbench: median ms per fit, %d x %d grid, 13 x 16 net, x y z s t</text>\n",
            scan->rows, scan->cols);
    for (i = 0; i < n; i++) {
        int y = 40 + i * (bar + 10);
        double len = mx > 0 ? 380.0 * rs[i].median_ms / mx : 0;
        fprintf(o.f, "<text x=\"10\" y=\"%d\">%s</text>\n", y + bar / 2 + 4, rs[i].name);
        fprintf(o.f, "<rect x=\"190\" y=\"%d\" width=\"%.1f\" height=\"%d\" fill=\"%s\"/>\n", y,
                len < 1 ? 1 : len, bar, strcmp(rs[i].path, "separable") ? "#c0504d" : "#4f81bd");
        fprintf(o.f, "<text x=\"%.1f\" y=\"%d\">%.3f ms</text>\n", 195 + len, y + bar / 2 + 4,
                rs[i].median_ms);
    }
    fprintf(o.f, "</svg>\n");
    return tool_out_commit(&o);
}

static int usage(FILE *f)
{
    fprintf(f, "usage: fitbench [--repeats N] [--rows R] [--cols C] [--csv FILE] [--svg FILE] [--clock cpu|wall]\n"
               "       fitbench --grid SCAN.fsg [--param equidistant|chord] [--path auto|separable|general]\n"
               "                [--smooth auto|none|LAMBDA] [--repeats N] [--mask-out MASK.fsm] [--csv FILE]\n");
    return f == stdout ? 0 : 2;
}

int main(int argc, char **argv)
{
    const char *csv = NULL, *svg = NULL, *grid = NULL, *mask_out = NULL, *v;
    fsp_param_kind kind = FSP_PARAM_EQUIDISTANT;
    fsp_fit_path path = FSP_FIT_AUTO;
    double smooth = FSP_FIT_SMOOTH_AUTO;
    fsp_synth_desc sd = { 200, 200, 0, 0, 0 };
    fsp_landmarks lm;
    result rs[16];
    int repeats = 51, n = 0, i;
    long x;
    FILE *out = stdout;
    tool_name = "fitbench";
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help"))
            return usage(stdout);
        if (i + 1 >= argc) {
            tool_error("unknown option or missing value: '%s'", a);
            return usage(stderr);
        }
        v = argv[++i];
        if (!strcmp(a, "--repeats") && tool_parse_int(v, 1, 100000, &x) == 0)
            repeats = (int)x;
        else if (!strcmp(a, "--clock") && (!strcmp(v, "cpu") || !strcmp(v, "wall")))
            wall_clock = !strcmp(v, "wall");
        else if (!strcmp(a, "--rows") && tool_parse_int(v, 8, FSP_SCAN_MAX_ROWS, &x) == 0)
            sd.rows = (int)x;
        else if (!strcmp(a, "--cols") && tool_parse_int(v, 8, FSP_SCAN_MAX_COLS, &x) == 0)
            sd.cols = (int)x;
        else if (!strcmp(a, "--csv"))
            csv = v;
        else if (!strcmp(a, "--svg"))
            svg = v;
        else if (!strcmp(a, "--grid"))
            grid = v;
        else if (!strcmp(a, "--mask-out"))
            mask_out = v;
        else if (!strcmp(a, "--smooth") && (!strcmp(v, "auto") || !strcmp(v, "none") ||
                                            (tool_parse_real(v, &smooth) == 0 && smooth > 0 && smooth <= 1e6)))
            smooth = !strcmp(v, "auto") ? FSP_FIT_SMOOTH_AUTO : !strcmp(v, "none") ? FSP_FIT_SMOOTH_NONE : smooth;
        else if (!strcmp(a, "--param") && fsp_param_kind_parse(v, &kind) == FSP_OK && kind != FSP_PARAM_PINNED)
            ;
        else if (!strcmp(a, "--path") && (!strcmp(v, "auto") || !strcmp(v, "separable") || !strcmp(v, "general")))
            path = !strcmp(v, "auto") ? FSP_FIT_AUTO : !strcmp(v, "separable") ? FSP_FIT_SEPARABLE : FSP_FIT_GENERAL;
        else {
            tool_error("bad option or value: %s %s", a, v);
            return usage(stderr);
        }
    }
    if (csv && !(out = fopen(csv, "w"))) {
        tool_error("%s: cannot write", csv);
        return 1;
    }
    fputs(header, out);
    if (grid) {
        if (!(scan = tool_load_scan(grid)) || !(params = tool_params_new(scan->rows, scan->cols)))
            return 1;
        if ((kind == FSP_PARAM_CHORD ? fsp_param_chord(params, scan)
                                     : fsp_param_equidistant(params, scan)) != FSP_OK) {
            tool_error("%s: cannot make %s parameters", grid, fsp_param_kind_name(kind));
            return 1;
        }
        fsp_mask_init(&mask);
        rs[0].name = "grid";
        rs[0].param = fsp_param_kind_name(kind);
        if (time_case(&rs[0], scan, params, path, smooth, 0, repeats, mask_out) != 0)
            return 1;
        print_row(out, &rs[0], 0, 0);
        return out != stdout && fclose(out) != 0;
    }

    {
        int rows = sd.rows ? sd.rows : 200, cols = sd.cols ? sd.cols : 200;
        if (!(scan = tool_scan_new(rows, cols)) || !(holed = tool_scan_new(rows, cols)) ||
            !(params = tool_params_new(rows, cols)) || !(chord = tool_params_new(rows, cols)) ||
            !(pinned = tool_params_new(rows, cols)))
            return 1;
    }
    fsp_synth_face(scan, &lm, &sd);
    fsp_scan_copy(holed, scan);
    {
        uint64_t s = 12345;
        for (i = 0; i < scan->rows * scan->cols; i++) {
            s = s * 6364136223846793005ull + 1442695040888963407ull;
            if ((s >> 33) % 10 == 0)
                holed->valid[i] = 0;
        }
    }
    fsp_mask_init(&mask);
    fsp_param_equidistant(params, scan);
    fsp_param_chord(chord, scan);
    fsp_param_pinned(pinned, scan, &lm, NULL);
    {
        /* The reference is the plain least-squares fit (no smoothness term), as compared
         * with scipy; the other rows use the library's defaults unless named. Every repeat
         * runs every case once, interleaved, so that load from other jobs falls on all
         * cases alike, and takes the CPU and the elapsed time of each. The derived rows
         * are differences within the same repeat: first_round = pinned_correct1 -
         * general_pinned (the coarse stage, then a refit), correction_round =
         * (pinned_correct3 - pinned_correct1) / 2 (a plain round: projection and refit),
         * mean_round = (pinned_correct3 - general_pinned) / 3. */
        static const struct {
            const char *name;
            int scan, params; /* 0 full, 1 holed; 0 equidistant, 1 chord, 2 pinned */
            fsp_fit_path path;
            fsp_real smooth;
            int corrections;
        } cases[] = {
            { "separable", 0, 0, FSP_FIT_SEPARABLE, NONE, 0 },
            { "separable_auto", 0, 0, FSP_FIT_SEPARABLE, 0, 0 },
            { "separable_smooth", 0, 0, FSP_FIT_SEPARABLE, FSP_FIT_SMOOTH_DEFAULT, 0 },
            { "general", 0, 0, FSP_FIT_GENERAL, NONE, 0 },
            { "general_auto", 0, 0, FSP_FIT_GENERAL, 0, 0 },
            { "general_smooth", 0, 0, FSP_FIT_GENERAL, FSP_FIT_SMOOTH_DEFAULT, 0 },
            { "general_missing10", 1, 0, FSP_FIT_GENERAL, 0, 0 },
            { "separable_chord", 0, 1, FSP_FIT_SEPARABLE, NONE, 0 },
            { "general_pinned", 0, 2, FSP_FIT_AUTO, 0, 0 },
            { "pinned_correct1", 0, 2, FSP_FIT_AUTO, 0, 1 },
            { "pinned_correct3", 0, 2, FSP_FIT_AUTO, 0, 3 },
        };
        enum { NCASE = sizeof cases / sizeof cases[0], NROW = NCASE + 3, PIN = 8, C1 = 9, C3 = 10 };
        static const char *const param_names[] = { "equidistant", "chord", "pinned" };
        static const char *const derived[] = { "first_round", "correction_round", "mean_round" };
        const fsp_params *ps[3];
        double *t = malloc(sizeof *t * (size_t)repeats * NROW);
        double *tw = malloc(sizeof *tw * (size_t)repeats * NROW);
        size_t size = fsp_fit_workspace_size(scan);
        void *work = malloc(size);
        int c, k, clk;
        ps[0] = params;
        ps[1] = chord;
        ps[2] = pinned;
        if (!t || !tw || !work) {
            tool_error("out of memory");
            return 1;
        }
        for (c = 0; c < NCASE; c++) {
            fsp_fit_desc desc;
            fsp_fit_report rep;
            fsp_diag diag = { 0, 0, -1, "", "" };
            memset(&desc, 0, sizeof desc);
            desc.path = cases[c].path;
            desc.smooth = cases[c].smooth;
            desc.corrections = cases[c].corrections;
            if (fsp_fit_grid(&mask, cases[c].scan ? holed : scan, ps[cases[c].params], &desc,
                             work, size, &rep, &diag) != FSP_OK) {
                tool_report(cases[c].name, FSP_E_SINGULAR, &diag);
                return 1;
            }
            rs[c].name = cases[c].name;
            rs[c].param = param_names[cases[c].params];
            rs[c].path = rep.path == FSP_FIT_SEPARABLE ? "separable" : "general";
            rs[c].points = rep.points;
            rs[c].rms = rep.errors.rms;
            rs[c].repeats = repeats;
        }
        for (k = 0; k < repeats; k++)
            for (c = 0; c < NCASE; c++) {
                fsp_fit_desc desc;
                double t0, w0;
                memset(&desc, 0, sizeof desc);
                desc.path = cases[c].path;
                desc.smooth = cases[c].smooth;
                desc.corrections = cases[c].corrections;
                desc.skip_errors = 1;
                t0 = bench_now();
                w0 = tool_now();
                fsp_fit_grid(&mask, cases[c].scan ? holed : scan, ps[cases[c].params], &desc,
                             work, size, NULL, NULL);
                t[c * repeats + k] = 1e3 * (bench_now() - t0);
                tw[c * repeats + k] = 1e3 * (tool_now() - w0);
            }
        for (clk = 0; clk < 2; clk++) {
            double *xs = clk ? tw : t;
            for (k = 0; k < repeats; k++) {
                xs[NCASE * repeats + k] = xs[C1 * repeats + k] - xs[PIN * repeats + k];
                xs[(NCASE + 1) * repeats + k] = (xs[C3 * repeats + k] - xs[C1 * repeats + k]) / 2;
                xs[(NCASE + 2) * repeats + k] = (xs[C3 * repeats + k] - xs[PIN * repeats + k]) / 3;
            }
        }
        for (c = NCASE; c < NROW; c++) {
            rs[c] = rs[c == NCASE ? C1 : C3];
            rs[c].name = derived[c - NCASE];
        }
        for (c = 0; c < NROW; c++) {
            double *tc = t + c * repeats;
            rs[c].median_ms = median_of(tc, repeats);
            rs[c].min_ms = tc[0];
            rs[c].p90_ms = tc[(int)(0.9 * (repeats - 1))];
            rs[c].wall_median_ms = median_of(tw + c * repeats, repeats);
        }
        n = NROW;
        free(t);
        free(tw);
        free(work);
    }
    for (i = 0; i < n; i++)
        print_row(out, &rs[i], rs[0].median_ms, rs[0].wall_median_ms);
    if (out != stdout && fclose(out) != 0) {
        tool_error("%s: write failed", csv);
        return 1;
    }
    if (svg && write_svg(svg, rs, n) != 0)
        return 1;
    return 0;
}
