/* bench/clipbench.c — every line clipper of the clip module on random convex polyhedra
 * (one CSV row per method, family and size; an SVG plot), or on the user's own polyhedron
 * and lines (--polyhedron FILE.obj --lines FILE). See man/clipbench.1. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tool.h"
#include "kit/clipkit.h"

#define MAX_SIZES 32
#define NMETHODS 5 /* the timed methods: FSP_CLIP_CYRUS_BECK_SCALAR .. FSP_CLIP_WALK */

typedef struct options {
    char families[4];
    int nfamilies;
    int sizes[MAX_SIZES];
    int nsizes;
    long lines;
    long time_lines;
    long degenerate;
    int repeats;
    uint64_t seed;
    kit_hits hits;
    int segments;
    int verify;
    int quiet;
    const char *csv, *svg;
    const char *polyhedron, *lines_file;
    int method; /* -1: all */
    fsp_clip_desc desc; /* desc.simd from --simd */
} options;

typedef struct row {
    int method;
    char family;
    int facets;
    long lines, hits, mismatches;
    double ns_line, speedup;
} row;

static void usage(void)
{
    fprintf(stderr,
            "usage: clipbench [--family T,S,E] [--sizes 4,8,...,16384] [--lines N] [--seed S]\n"
            "                 [--hits all|none|mixed] [--segments] [--verify] [--degenerate N]\n"
            "                 [--time-lines N] [--repeats R] [--simd auto|portable|avx2|avx512]\n"
            "                 [--csv FILE] [--svg FILE] [--quiet]\n"
            "       clipbench --polyhedron FILE.obj --lines FILE [--method M|all]\n"
            "                 [--simd auto|portable|avx2|avx512] [--csv FILE]\n");
}

static int parse_sizes(options *o, const char *s)
{
    char buf[512], *tok, *save = NULL;
    if (strlen(s) >= sizeof buf)
        return -1;
    strcpy(buf, s);
    o->nsizes = 0;
    for (tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        long v;
        if (o->nsizes == MAX_SIZES || tool_parse_int(tok, 4, 1 << 20, &v) != 0)
            return -1;
        o->sizes[o->nsizes++] = (int)v;
    }
    return o->nsizes ? 0 : -1;
}

static int parse_families(options *o, const char *s)
{
    o->nfamilies = 0;
    for (; *s; s++) {
        if (*s == ',')
            continue;
        if ((*s != 'T' && *s != 'S' && *s != 'E') || o->nfamilies == 3)
            return -1;
        o->families[o->nfamilies++] = *s;
    }
    return o->nfamilies ? 0 : -1;
}

static int method_by_name(const char *s)
{
    int m;
    if (strcmp(s, "all") == 0)
        return -1;
    for (m = 0; m < FSP_CLIP_METHOD_COUNT; m++)
        if (strcmp(s, fsp_clip_method_name((fsp_clip_method)m)) == 0)
            return m;
    return -2;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* ---------------------------------------------------------------------- the plot */

static const char *const colours[NMETHODS] = { "#d62728", "#ff7f0e", "#2ca02c", "#1f77b4",
                                               "#9467bd" };

/* The line style of each family: T solid, then dashed, then dotted. */
static const char *const dashes[3] = { "", " stroke-dasharray=\"6 4\"",
                                       " stroke-dasharray=\"2 3\"" };

static int write_svg(const char *path, const row *rows, int nrows, const options *o)
{
    tool_out out;
    FILE *f;
    const double W = 760, H = 520, L = 80, R = 200, T = 40, B = 60;
    double xmin = 1e300, xmax = 0, ymin = 1e300, ymax = 0, lx0, lx1, ly0, ly1;
    int i, m, fam, e;
    for (i = 0; i < nrows; i++) {
        xmin = fmin(xmin, rows[i].facets);
        xmax = fmax(xmax, rows[i].facets);
        ymin = fmin(ymin, rows[i].ns_line);
        ymax = fmax(ymax, rows[i].ns_line);
    }
    if (nrows == 0)
        return 0;
    lx0 = floor(log10(xmin));
    lx1 = ceil(log10(xmax));
    ly0 = floor(log10(ymin));
    ly1 = ceil(log10(ymax));
    if (lx1 <= lx0)
        lx1 = lx0 + 1;
    if (ly1 <= ly0)
        ly1 = ly0 + 1;
    if (tool_out_open(&out, path) != 0)
        return -1;
    f = out.f;
#define X(v) (L + (W - L - R) * (log10(v) - lx0) / (lx1 - lx0))
#define Y(v) (H - B - (H - T - B) * (log10(v) - ly0) / (ly1 - ly0))
    fprintf(f, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%g\" height=\"%g\" "
               "viewBox=\"0 0 %g %g\" font-family=\"sans-serif\" font-size=\"12\">\n",
            W, H, W, H);
    fprintf(f, "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n");
    fprintf(f, "<text x=\"%g\" y=\"24\" font-size=\"15\">clipbench: ns per line against "
               "facets N (log-log)%s</text>\n",
            L, o->segments ? ", segments" : "");
    for (e = (int)lx0; e <= (int)lx1; e++) {
        double x = L + (W - L - R) * (e - lx0) / (lx1 - lx0);
        fprintf(f, "<line x1=\"%.1f\" y1=\"%g\" x2=\"%.1f\" y2=\"%g\" stroke=\"#ddd\"/>\n", x, T,
                x, H - B);
        fprintf(f, "<text x=\"%.1f\" y=\"%g\" text-anchor=\"middle\">1e%d</text>\n", x,
                H - B + 18, e);
    }
    for (e = (int)ly0; e <= (int)ly1; e++) {
        double y = H - B - (H - T - B) * (e - ly0) / (ly1 - ly0);
        fprintf(f, "<line x1=\"%g\" y1=\"%.1f\" x2=\"%g\" y2=\"%.1f\" stroke=\"#ddd\"/>\n", L, y,
                W - R, y);
        fprintf(f, "<text x=\"%g\" y=\"%.1f\" text-anchor=\"end\">1e%d</text>\n", L - 6, y + 4,
                e);
    }
    fprintf(f, "<rect x=\"%g\" y=\"%g\" width=\"%g\" height=\"%g\" fill=\"none\" "
               "stroke=\"black\"/>\n",
            L, T, W - L - R, H - T - B);
    fprintf(f, "<text x=\"%g\" y=\"%g\" text-anchor=\"middle\">facets N</text>\n",
            L + (W - L - R) / 2, H - 18);
    fprintf(f, "<text transform=\"translate(20 %g) rotate(-90)\" text-anchor=\"middle\">"
               "ns per line (median)</text>\n",
            T + (H - T - B) / 2);
    for (fam = 0; fam < o->nfamilies; fam++)
        for (m = 0; m < NMETHODS; m++) {
            int first = 1;
            fprintf(f, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"2\"%s points=\"",
                    colours[m], dashes[fam]);
            for (i = 0; i < nrows; i++)
                if (rows[i].method == m && rows[i].family == o->families[fam]) {
                    fprintf(f, "%s%.1f,%.1f", first ? "" : " ", X(rows[i].facets),
                            Y(rows[i].ns_line));
                    first = 0;
                }
            fprintf(f, "\"/>\n");
        }
    for (m = 0; m < NMETHODS; m++) {
        double y = T + 16 + 20 * m;
        fprintf(f, "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"%s\" "
                   "stroke-width=\"2\"/>\n",
                W - R + 12, y, W - R + 40, y, colours[m]);
        fprintf(f, "<text x=\"%g\" y=\"%g\">%s</text>\n", W - R + 46, y + 4,
                fsp_clip_method_name((fsp_clip_method)m));
    }
    for (fam = 0; fam < o->nfamilies; fam++) {
        double y = T + 16 + 20 * (NMETHODS + 1 + fam);
        fprintf(f, "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"black\" "
                   "stroke-width=\"2\"%s/>\n",
                W - R + 12, y, W - R + 40, y, dashes[fam]);
        fprintf(f, "<text x=\"%g\" y=\"%g\">family %c</text>\n", W - R + 46, y + 4,
                o->families[fam]);
    }
    fprintf(f, "</svg>\n");
#undef X
#undef Y
    return tool_out_commit(&out);
}

/* ------------------------------------------------------------------- the sweep */

static void print_row(FILE *f, const row *r)
{
    fprintf(f, "%s,%c,%d,%ld,%ld,%.2f,%.4f,%ld,%.2f\n",
            fsp_clip_method_name((fsp_clip_method)r->method), r->family, r->facets, r->lines,
            r->hits, r->ns_line, r->ns_line / r->facets, r->mismatches, r->speedup);
}

static int sweep(const options *o)
{
    row *rows = malloc(sizeof(row) * (size_t)(MAX_SIZES * 2 * NMETHODS));
    int nrows = 0, fam, si, m, rep, st = TOOL_EXIT_OK;
    long nl = o->lines, nt = o->time_lines < o->lines ? o->time_lines : o->lines;
    fsp_clip_line *lines = malloc(sizeof *lines * (size_t)(nl > 0 ? nl : 1));
    fsp_clip_line *deg = malloc(sizeof *deg * (size_t)(o->degenerate > 0 ? o->degenerate : 1));
    double *times = malloc(sizeof(double) * (size_t)o->repeats * NMETHODS);
    tool_out csv;
    FILE *cf = stdout;
    if (!rows || !lines || !deg || !times) {
        tool_error("out of memory");
        return TOOL_EXIT_FAIL;
    }
    if (o->csv) {
        if (tool_out_open(&csv, o->csv) != 0)
            return TOOL_EXIT_FAIL;
        cf = csv.f;
    }
    fprintf(cf, "method,family,facets,lines,hits,ns_per_line,ns_per_facet,mismatches,"
                "speedup_vs_scalar\n");
    if (cf != stdout)
        printf("method,family,facets,lines,hits,ns_per_line,ns_per_facet,mismatches,"
               "speedup_vs_scalar\n");
    for (fam = 0; fam < o->nfamilies; fam++)
        for (si = 0; si < o->nsizes; si++) {
            kit_poly k;
            fsp_diag d;
            kit_rng rng;
            int n = o->sizes[si];
            long hits[NMETHODS], bad[NMETHODS], i;
            uint64_t pseed = o->seed * 1000003u + (uint64_t)(fam * 100 + si);
            int got = o->families[fam] == 'T'   ? kit_family_t(&k, n, pseed)
                      : o->families[fam] == 'S' ? kit_family_s(&k, n, pseed)
                                                : kit_family_e(&k, n, pseed);
            if (got != 0 || kit_build_desc(&k, &o->desc, &d) != FSP_OK) {
                tool_error("family %c, %d facets: qhull or fsp_clip_build failed (%s)",
                           o->families[fam], n, d.message);
                st = TOOL_EXIT_FAIL;
                continue;
            }
            rng.s = pseed ^ 0xC11Bull;
            kit_lines(lines, (int)nl, k.clip, &rng, o->hits, o->segments);
            /* Timing: every repeat runs each method once over the first nt lines, methods
             * interleaved so drift of the machine hits all alike; the median is kept. */
            for (m = 0; m < NMETHODS; m++) {
                hits[m] = 0;
                bad[m] = o->verify ? 0 : -1;
            }
            for (rep = -1; rep < o->repeats; rep++)
                for (m = 0; m < NMETHODS; m++) {
                    fsp_clip_result res;
                    long h = 0;
                    double t0 = tool_now();
                    for (i = 0; i < nt; i++)
                        h += fsp_clip_run(&res, (fsp_clip_method)m, k.clip, &lines[i],
                                          k.scratch);
                    if (rep >= 0)
                        times[m * o->repeats + rep] = (tool_now() - t0) * 1e9 / (double)nt;
                    hits[m] = h;
                }
            if (o->verify) {
                long nd = kit_degenerate_lines(deg, (int)o->degenerate, &k, &rng), j;
                tool_progress p;
                tool_progress_begin(&p, (int)(nl / 1000), o->quiet);
                for (m = 0; m < NMETHODS; m++)
                    hits[m] = 0;
                for (j = 0; j < nl + nd; j++) {
                    const fsp_clip_line *L = j < nl ? &lines[j] : &deg[j - nl];
                    fsp_clip_result want, res;
                    kit_oracle(&want, k.clip, L);
                    for (m = 0; m < NMETHODS; m++) {
                        fsp_clip_run(&res, (fsp_clip_method)m, k.clip, L, k.scratch);
                        if (j < nl)
                            hits[m] += res.hit;
                        if (kit_mismatch(&res, &want, k.clip, L)) {
                            if (bad[m] < 3)
                                tool_error("mismatch: %s %c%d line %ld: hit %d t %.17g %.17g, "
                                           "oracle hit %d t %.17g %.17g",
                                           fsp_clip_method_name((fsp_clip_method)m),
                                           o->families[fam], n, j, res.hit, res.t_in,
                                           res.t_out, want.hit, want.t_in, want.t_out);
                            bad[m]++;
                        }
                    }
                    if (j % 1000 == 0)
                        tool_progress_step(&p, (int)(j / 1000), "verify");
                }
                tool_progress_end(&p);
            }
            for (m = 0; m < NMETHODS; m++) {
                row *r = &rows[nrows++];
                qsort(times + m * o->repeats, (size_t)o->repeats, sizeof(double), cmp_double);
                r->method = m;
                r->family = o->families[fam];
                r->facets = k.nf;
                r->lines = o->verify ? nl : nt;
                r->hits = hits[m];
                r->mismatches = bad[m];
                r->ns_line = times[m * o->repeats + o->repeats / 2];
            }
            for (m = 0; m < NMETHODS; m++) {
                row *r = &rows[nrows - NMETHODS + m];
                r->speedup = rows[nrows - NMETHODS].ns_line / r->ns_line;
                if (o->verify && r->hits != rows[nrows - NMETHODS].hits)
                    tool_error("hit counts differ between methods");
                print_row(cf, r);
                if (cf != stdout)
                    print_row(stdout, r);
                if (r->mismatches > 0)
                    st = TOOL_EXIT_FAIL;
            }
            fflush(stdout);
            kit_free(&k);
        }
    if (o->csv && tool_out_commit(&csv) != 0)
        st = TOOL_EXIT_FAIL;
    if (o->svg && write_svg(o->svg, rows, nrows, o) != 0)
        st = TOOL_EXIT_FAIL;
    if (!o->quiet && kit_oracle_exact_calls)
        fprintf(stderr, "clipbench: the oracle settled %ld close queries exactly\n",
                kit_oracle_exact_calls);
    free(rows);
    free(lines);
    free(deg);
    free(times);
    return st;
}

/* ------------------------------------------------------------- the user's data */

/* Reads "px py pz dx dy dz [t0 t1]" lines; '#' comments, blank lines, CRLF. */
static fsp_clip_line *read_lines(const char *path, long *count, int **line_no)
{
    size_t len;
    char *buf = tool_read_file(path, &len), *p, *end;
    long n = 0, cap = 0;
    int ln = 0;
    fsp_clip_line *out = NULL;
    if (!buf)
        return NULL;
    *line_no = NULL;
    p = buf;
    end = buf + len;
    while (p < end) {
        char *e = memchr(p, '\n', (size_t)(end - p)), *hash, *q;
        double v[8];
        int k = 0;
        if (!e)
            e = end;
        *e = '\0';
        ln++;
        if ((hash = strchr(p, '#')))
            *hash = '\0';
        q = p;
        for (;;) {
            char *stop;
            while (*q == ' ' || *q == '\t' || *q == '\r')
                q++;
            if (!*q)
                break;
            if (k == 8) {
                tool_error("%s:%d: more than 8 numbers (px py pz dx dy dz [t0 t1])", path, ln);
                goto fail;
            }
            errno = 0;
            v[k] = strtod(q, &stop);
            if (stop == q || (*stop && *stop != ' ' && *stop != '\t' && *stop != '\r')) {
                tool_error("%s:%d: '%.20s' is not a number", path, ln, q);
                goto fail;
            }
            if (!isfinite(v[k]) && !(k >= 6 && isinf(v[k]))) {
                tool_error("%s:%d: number %d is not finite", path, ln, k + 1);
                goto fail;
            }
            k++;
            q = stop;
        }
        p = e + 1;
        if (k == 0)
            continue;
        if (k != 6 && k != 8) {
            tool_error("%s:%d: expected 6 numbers (px py pz dx dy dz) or 8 (with t0 t1), got %d",
                       path, ln, k);
            goto fail;
        }
        if (k == 8 && !(v[6] <= v[7])) {
            tool_error("%s:%d: t0 %g is greater than t1 %g", path, ln, v[6], v[7]);
            goto fail;
        }
        if (n == cap) {
            fsp_clip_line *nb;
            int *nl;
            cap = cap ? 2 * cap : 256;
            nb = realloc(out, sizeof *out * (size_t)cap);
            nl = realloc(*line_no, sizeof(int) * (size_t)cap);
            if (!nb || !nl) {
                free(nb ? nb : out);
                free(nl ? nl : *line_no);
                out = NULL;
                *line_no = NULL;
                tool_error("%s: out of memory", path);
                goto fail;
            }
            out = nb;
            *line_no = nl;
        }
        memcpy(out[n].p, v, 3 * sizeof(double));
        memcpy(out[n].s, v + 3, 3 * sizeof(double));
        out[n].t0 = k == 8 ? v[6] : -INFINITY;
        out[n].t1 = k == 8 ? v[7] : INFINITY;
        (*line_no)[n] = ln;
        n++;
    }
    free(buf);
    *count = n;
    if (!out) {
        out = malloc(sizeof *out);
        *line_no = malloc(sizeof(int));
    }
    return out;
fail:
    free(buf);
    free(out);
    free(*line_no);
    *line_no = NULL;
    return NULL;
}

static int user_data(const options *o)
{
    size_t len, ws;
    char *buf = tool_read_file(o->polyhedron, &len);
    fsp_mesh mesh;
    fsp_diag d;
    fsp_result r;
    fsp_polyhedron poly;
    fsp_clip_poly *clip = NULL;
    double *v = NULL;
    int *fs = NULL, *fv = NULL, *fl = NULL, *line_no = NULL, st = TOOL_EXIT_FAIL, m;
    void *work = NULL, *scratch = NULL;
    fsp_clip_line *lines = NULL;
    long n = 0, i;
    tool_out out;
    FILE *f = stdout;
    if (!buf)
        return TOOL_EXIT_FAIL;
    memset(&d, 0, sizeof d);
    /* The OBJ's polygons as the file gives them: a count pass, then a storing pass that
     * keeps the faces (no fans: the facets are the polyhedron's). */
    memset(&mesh, 0, sizeof mesh);
    if ((r = fsp_mesh_read_obj(&mesh, buf, len, &d)) != FSP_OK) {
        tool_report(o->polyhedron, r, &d);
        goto done;
    }
    v = malloc(sizeof(double) * 3 * (size_t)mesh.nvertices);
    fs = malloc(sizeof(int) * ((size_t)mesh.nfaces + 1));
    fv = malloc(sizeof(int) * (size_t)mesh.nindices);
    fl = malloc(sizeof(int) * (size_t)mesh.nfaces);
    if (!v || !fs || !fv || !fl) {
        tool_error("%s: out of memory", o->polyhedron);
        goto done;
    }
    mesh.positions = (fsp_real(*)[3])v;
    mesh.max_vertices = mesh.nvertices;
    mesh.face_start = fs;
    mesh.face_vertices = fv;
    mesh.face_line = fl;
    mesh.max_faces = mesh.nfaces;
    mesh.max_indices = mesh.nindices;
    if ((r = fsp_mesh_read_obj(&mesh, buf, len, &d)) != FSP_OK) {
        tool_report(o->polyhedron, r, &d);
        goto done;
    }
    poly.vertices = v;
    poly.nvertices = mesh.nvertices;
    poly.facet_start = fs;
    poly.facet_vertices = fv;
    poly.nfacets = mesh.nfaces;
    poly.planes = NULL;
    ws = fsp_clip_workspace_size(mesh.nvertices, mesh.nfaces, mesh.nindices);
    work = ws ? malloc(ws) : NULL;
    if (!work) {
        tool_error("%s: too large for the clip module", o->polyhedron);
        goto done;
    }
    memset(&d, 0, sizeof d);
    if ((r = fsp_clip_build(&clip, &poly, &o->desc, work, ws, &d)) != FSP_OK) {
        int face;
        if (sscanf(d.field, "facet %d", &face) == 1 && face >= 0 && face < mesh.nfaces) {
            d.line = fl[face];
            snprintf(d.field, sizeof d.field, "face %d", face);
        }
        fprintf(stderr, "%s: %s: not a closed convex polyhedron\n", tool_name, o->polyhedron);
        tool_report(o->polyhedron, r, &d);
        goto done;
    }
    scratch = malloc(fsp_clip_scratch_size(clip));
    lines = read_lines(o->lines_file, &n, &line_no);
    if (!scratch || !lines)
        goto done;
    if (o->csv) {
        if (tool_out_open(&out, o->csv) != 0)
            goto done;
        f = out.f;
    }
    fprintf(f, "method,line,hit,t_in,t_out,facet_in,facet_out\n");
    for (i = 0; i < n; i++)
        for (m = 0; m < NMETHODS; m++) {
            fsp_clip_result res;
            if (o->method >= 0 && m != o->method)
                continue;
            fsp_clip_run(&res, (fsp_clip_method)m, clip, &lines[i], scratch);
            if (res.hit)
                fprintf(f, "%s,%d,1,%.17g,%.17g,%d,%d\n",
                        fsp_clip_method_name((fsp_clip_method)m), line_no[i], res.t_in + 0.0,
                        res.t_out + 0.0, res.facet_in, res.facet_out); /* + 0.0: no "-0" */
            else
                fprintf(f, "%s,%d,0,nan,nan,-1,-1\n", fsp_clip_method_name((fsp_clip_method)m),
                        line_no[i]);
        }
    if (o->method == FSP_CLIP_EXACT)
        for (i = 0; i < n; i++) {
            fsp_clip_result res;
            fsp_clip_exact(&res, clip, &lines[i]);
            if (res.hit)
                fprintf(f, "exact,%d,1,%.17g,%.17g,%d,%d\n", line_no[i], res.t_in + 0.0,
                        res.t_out + 0.0, res.facet_in, res.facet_out);
            else
                fprintf(f, "exact,%d,0,nan,nan,-1,-1\n", line_no[i]);
        }
    if (o->csv) {
        if (tool_out_commit(&out) != 0)
            goto done;
    } else if (fflush(stdout) != 0 || ferror(stdout)) {
        tool_error("writing the output failed");
        goto done;
    }
    st = TOOL_EXIT_OK;
done:
    free(buf);
    free(v);
    free(fs);
    free(fv);
    free(fl);
    free(work);
    free(scratch);
    free(lines);
    free(line_no);
    return st;
}

int main(int argc, char **argv)
{
    options o;
    static const int default_sizes[] = { 4, 8, 16, 32, 64, 128, 256, 512, 1024, 2048, 4096,
                                         8192, 16384 };
    const char *lines_arg = NULL;
    int i;
    tool_name = "clipbench";
    memset(&o, 0, sizeof o);
    o.families[0] = 'T';
    o.families[1] = 'S';
    o.nfamilies = 2;
    memcpy(o.sizes, default_sizes, sizeof default_sizes);
    o.nsizes = (int)(sizeof default_sizes / sizeof default_sizes[0]);
    o.lines = 20000;
    o.time_lines = 20000;
    o.degenerate = 9000;
    o.repeats = 7;
    o.seed = 1;
    o.hits = KIT_MIXED;
    o.method = -1;
    /* FSP_CLIP_SIMD caps the path like --simd (which wins); a cap above the CPU's is no
     * error here: it only caps. */
    if (kit_simd_env() < 0) {
        tool_error("FSP_CLIP_SIMD: '%s' is not auto, portable, avx2 or avx512",
                   getenv("FSP_CLIP_SIMD"));
        return TOOL_EXIT_USAGE;
    }
    o.desc.simd = (fsp_clip_simd)kit_simd_env();
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        long x;
        int takes = 1;
        if (strcmp(a, "--segments") == 0) {
            o.segments = 1;
            takes = 0;
        } else if (strcmp(a, "--verify") == 0) {
            o.verify = 1;
            takes = 0;
        } else if (strcmp(a, "--quiet") == 0) {
            o.quiet = 1;
            takes = 0;
        } else if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            usage();
            return TOOL_EXIT_OK;
        } else if (!val) {
            tool_error("%s needs a value", a);
            usage();
            return TOOL_EXIT_USAGE;
        } else if (strcmp(a, "--family") == 0) {
            if (parse_families(&o, val) != 0) {
                tool_error("--family: '%s' is not a list of T, S and E", val);
                return TOOL_EXIT_USAGE;
            }
        } else if (strcmp(a, "--sizes") == 0) {
            if (parse_sizes(&o, val) != 0) {
                tool_error("--sizes: '%s' is not a list of at most %d sizes 4..1048576", val,
                           MAX_SIZES);
                return TOOL_EXIT_USAGE;
            }
        } else if (strcmp(a, "--lines") == 0) {
            lines_arg = val;
        } else if (strcmp(a, "--time-lines") == 0 || strcmp(a, "--repeats") == 0 ||
                   strcmp(a, "--degenerate") == 0 || strcmp(a, "--seed") == 0) {
            long lo = strcmp(a, "--degenerate") == 0 || strcmp(a, "--seed") == 0 ? 0 : 1;
            if (tool_parse_int(val, lo, 100000000L, &x) != 0) {
                tool_error("%s: '%s' is not an integer %ld..100000000", a, val, lo);
                return TOOL_EXIT_USAGE;
            }
            if (a[2] == 't')
                o.time_lines = x;
            else if (a[2] == 'r')
                o.repeats = (int)x;
            else if (a[2] == 'd')
                o.degenerate = x;
            else
                o.seed = (uint64_t)x;
        } else if (strcmp(a, "--hits") == 0) {
            if (strcmp(val, "all") == 0)
                o.hits = KIT_ALL;
            else if (strcmp(val, "none") == 0)
                o.hits = KIT_NONE;
            else if (strcmp(val, "mixed") == 0)
                o.hits = KIT_MIXED;
            else {
                tool_error("--hits: '%s' is not all, none or mixed", val);
                return TOOL_EXIT_USAGE;
            }
        } else if (strcmp(a, "--simd") == 0) {
            int k = kit_simd_name(val);
            if (k < 0) {
                tool_error("--simd: '%s' is not auto, portable, avx2 or avx512", val);
                return TOOL_EXIT_USAGE;
            }
            if ((k == FSP_CLIP_SIMD_AVX2 && !fsp_clip_simd_avx2()) ||
                (k == FSP_CLIP_SIMD_AVX512 && !fsp_clip_simd_avx512())) {
                tool_error("--simd: this CPU (or this build) has no %s path", val);
                return TOOL_EXIT_USAGE;
            }
            o.desc.simd = (fsp_clip_simd)k;
        } else if (strcmp(a, "--csv") == 0) {
            o.csv = val;
        } else if (strcmp(a, "--svg") == 0) {
            o.svg = val;
        } else if (strcmp(a, "--polyhedron") == 0) {
            o.polyhedron = val;
        } else if (strcmp(a, "--method") == 0) {
            o.method = method_by_name(val);
            if (o.method == -2) {
                tool_error("--method: unknown method '%s'", val);
                return TOOL_EXIT_USAGE;
            }
        } else {
            tool_error("unknown option %s", a);
            usage();
            return TOOL_EXIT_USAGE;
        }
        i += takes;
    }
    if (o.polyhedron) {
        if (!lines_arg) {
            tool_error("--polyhedron needs --lines FILE");
            return TOOL_EXIT_USAGE;
        }
        o.lines_file = lines_arg;
        return user_data(&o);
    }
    if (o.method != -1) {
        tool_error("--method applies to --polyhedron only");
        return TOOL_EXIT_USAGE;
    }
    if (lines_arg && tool_parse_int(lines_arg, 1, 100000000L, &o.lines) != 0) {
        tool_error("--lines: '%s' is not a count 1..100000000", lines_arg);
        return TOOL_EXIT_USAGE;
    }
    return sweep(&o);
}
