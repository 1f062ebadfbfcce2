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

#ifdef FSP_HAVE_EMBREE
#include <embree3/rtcore.h>
#endif

#define MAX_SIZES 32
#define MAX_RUNNERS 12

/* ------------------------------------------------------------------- the rows */

/* What a row times: a library method one line a call, a method through fsp_clip_batch, or
 * Embree (fast or robust mode). */
typedef enum run_kind { RUN_ONE, RUN_BATCH, RUN_EMBREE } run_kind;

typedef struct runner {
    char name[32];
    run_kind kind;
    int method; /* fsp_clip_method; for RUN_EMBREE 0 fast, 1 robust */
    int exact;  /* an exact method: its hits must agree with every other exact one */
} runner;

/* Embree's scene of one polyhedron: float vertices, the facets as triangle fans, and the
 * facet of each triangle; the bounding sphere the rays start outside of. */
typedef struct emb_poly {
#ifdef FSP_HAVE_EMBREE
    RTCScene scene[2]; /* fast, robust */
#endif
    int *tri_facet;
    double c[3], r;
} emb_poly;

#ifdef FSP_HAVE_EMBREE
static RTCDevice emb_device;

#if defined(__GNUC__) && defined(__x86_64__)
static int emb_avx512;

/* Embree's AVX-512 kernels return with zmm16..31 dirty, and the non-VEX SSE code after
 * them (this glue, then the next row) pays for it (measured: the textbook Cyrus-Beck 5x
 * slower in the next repeat); cleared after every ray, as the library's AVX-512 path does. */
__attribute__((target("avx512f"), noinline)) static void emb_clean(void)
{
    __asm__ volatile("vpxord %%zmm16, %%zmm16, %%zmm16\n\tvpxord %%zmm17, %%zmm17, %%zmm17\n\t"
                     "vpxord %%zmm18, %%zmm18, %%zmm18\n\tvpxord %%zmm19, %%zmm19, %%zmm19\n\t"
                     "vpxord %%zmm20, %%zmm20, %%zmm20\n\tvpxord %%zmm21, %%zmm21, %%zmm21\n\t"
                     "vpxord %%zmm22, %%zmm22, %%zmm22\n\tvpxord %%zmm23, %%zmm23, %%zmm23\n\t"
                     "vpxord %%zmm24, %%zmm24, %%zmm24\n\tvpxord %%zmm25, %%zmm25, %%zmm25\n\t"
                     "vpxord %%zmm26, %%zmm26, %%zmm26\n\tvpxord %%zmm27, %%zmm27, %%zmm27\n\t"
                     "vpxord %%zmm28, %%zmm28, %%zmm28\n\tvpxord %%zmm29, %%zmm29, %%zmm29\n\t"
                     "vpxord %%zmm30, %%zmm30, %%zmm30\n\tvpxord %%zmm31, %%zmm31, %%zmm31\n\t"
                     "vzeroupper" ::: "memory");
}
#define EMB_CLEAN() (emb_avx512 ? emb_clean() : (void)0)
#else
#define EMB_CLEAN() ((void)0)
#endif

static int emb_build(emb_poly *E, const kit_poly *k)
{
    int f, c, nt = k->fstart[k->nf] - 2 * k->nf, t = 0, m, v;
    double lo[3], hi[3];
    memset(E, 0, sizeof *E);
    if (!emb_device && !(emb_device = rtcNewDevice(NULL)))
        return -1;
#if defined(__GNUC__) && defined(__x86_64__)
    emb_avx512 = fsp_clip_simd_avx512();
#endif
    E->tri_facet = malloc(sizeof(int) * (size_t)nt);
    if (!E->tri_facet)
        return -1;
    for (c = 0; c < 3; c++)
        lo[c] = hi[c] = k->v[c];
    for (v = 0; v < k->nv; v++)
        for (c = 0; c < 3; c++) {
            lo[c] = fmin(lo[c], k->v[3 * v + c]);
            hi[c] = fmax(hi[c], k->v[3 * v + c]);
        }
    for (c = 0; c < 3; c++)
        E->c[c] = 0.5 * (lo[c] + hi[c]);
    for (v = 0; v < k->nv; v++) {
        double d2 = 0;
        for (c = 0; c < 3; c++)
            d2 += (k->v[3 * v + c] - E->c[c]) * (k->v[3 * v + c] - E->c[c]);
        E->r = fmax(E->r, sqrt(d2));
    }
    E->r = E->r * 1.01 + 1e-6;
    for (m = 0; m < 2; m++) {
        RTCGeometry g = rtcNewGeometry(emb_device, RTC_GEOMETRY_TYPE_TRIANGLE);
        float *vb = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                            3 * sizeof(float), (size_t)k->nv);
        unsigned *ib = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                               3 * sizeof(unsigned), (size_t)nt);
        for (v = 0; v < 3 * k->nv; v++)
            vb[v] = (float)k->v[v];
        for (f = 0, t = 0; f < k->nf; f++)
            for (c = k->fstart[f] + 1; c + 1 < k->fstart[f + 1]; c++, t++) {
                ib[3 * t] = (unsigned)k->fv[k->fstart[f]];
                ib[3 * t + 1] = (unsigned)k->fv[c];
                ib[3 * t + 2] = (unsigned)k->fv[c + 1];
                E->tri_facet[t] = f;
            }
        rtcCommitGeometry(g);
        E->scene[m] = rtcNewScene(emb_device);
        rtcSetSceneBuildQuality(E->scene[m], RTC_BUILD_QUALITY_HIGH);
        if (m)
            rtcSetSceneFlags(E->scene[m], RTC_SCENE_FLAG_ROBUST);
        rtcAttachGeometry(E->scene[m], g);
        rtcReleaseGeometry(g);
        rtcCommitScene(E->scene[m]);
    }
    return 0;
}

static void emb_free(emb_poly *E)
{
    if (E->tri_facet) {
        rtcReleaseScene(E->scene[0]);
        rtcReleaseScene(E->scene[1]);
    }
    free(E->tri_facet);
    memset(E, 0, sizeof *E);
}


/* The first surface point along dir from o (float), as a parameter along dir; -1: none. */
static double emb_ray(RTCScene scene, const double o[3], const double dir[3], double tfar,
                      unsigned *prim)
{
    struct RTCIntersectContext ctx;
    struct RTCRayHit rh;
    rtcInitIntersectContext(&ctx);
    rh.ray.org_x = (float)o[0];
    rh.ray.org_y = (float)o[1];
    rh.ray.org_z = (float)o[2];
    rh.ray.dir_x = (float)dir[0];
    rh.ray.dir_y = (float)dir[1];
    rh.ray.dir_z = (float)dir[2];
    rh.ray.tnear = 0;
    rh.ray.tfar = (float)tfar;
    rh.ray.mask = 0xffffffffu;
    rh.ray.flags = 0;
    rh.ray.time = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &ctx, &rh);
    EMB_CLEAN();
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID)
        return -1;
    *prim = rh.hit.primID;
    return rh.ray.tfar;
}

/* The line clipped by Embree: one ray from outside the bounding sphere along +s for the
 * entry and, on a hit, one along -s for the exit; then [t0, t1]. */
static int emb_clip(fsp_clip_result *res, const emb_poly *E, int robust, const fsp_clip_line *L)
{
    double w[3], ss = 0, ws = 0, ww = 0, h2, h, ta, tb, o[3], d[3], te, tx, lo, hi;
    unsigned pe = 0, px = 0;
    int i;
    for (i = 0; i < 3; i++) {
        w[i] = E->c[i] - L->p[i];
        ss += L->s[i] * L->s[i];
        ws += w[i] * L->s[i];
        ww += w[i] * w[i];
    }
    if (ss == 0)
        goto missed;
    h2 = (E->r * E->r - (ww - ws * ws / ss)) / ss;
    if (!(h2 > 0))
        goto missed;
    h = sqrt(h2);
    ta = ws / ss - h;
    tb = ws / ss + h;
    for (i = 0; i < 3; i++)
        o[i] = L->p[i] + ta * L->s[i];
    te = emb_ray(E->scene[robust], o, L->s, 2 * h, &pe);
    if (te < 0)
        goto missed;
    te += ta;
    for (i = 0; i < 3; i++) {
        o[i] = L->p[i] + tb * L->s[i];
        d[i] = -L->s[i];
    }
    tx = emb_ray(E->scene[robust], o, d, 2 * h, &px);
    tx = tx < 0 ? te : tb - tx;
    lo = te > L->t0 ? te : L->t0;
    hi = tx < L->t1 ? tx : L->t1;
    if (lo > hi)
        goto missed;
    res->hit = 1;
    res->t_in = lo;
    res->t_out = hi;
    res->facet_in = te > L->t0 ? E->tri_facet[pe] : -1;
    res->facet_out = tx < L->t1 ? E->tri_facet[px] : -1;
    return 1;
missed:
    res->hit = 0;
    res->t_in = res->t_out = 0;
    res->facet_in = res->facet_out = -1;
    return 0;
}
#endif

/* The rows of this build: the five methods, the two with a batch of their own, Embree. */
static int make_runners(runner *r)
{
    int n = 0, m;
    for (m = 0; m <= FSP_CLIP_WALK; m++, n++) {
        snprintf(r[n].name, sizeof r[n].name, "%s", fsp_clip_method_name((fsp_clip_method)m));
        r[n].kind = RUN_ONE;
        r[n].method = m;
        r[n].exact = 1;
    }
    for (m = 0; m < 2; m++, n++) {
        const fsp_clip_method b = m ? FSP_CLIP_WALK : FSP_CLIP_CYRUS_BECK_SIMD;
        snprintf(r[n].name, sizeof r[n].name, "%s_batch", fsp_clip_method_name(b));
        r[n].kind = RUN_BATCH;
        r[n].method = (int)b;
        r[n].exact = 1;
    }
#ifdef FSP_HAVE_EMBREE
    for (m = 0; m < 2; m++, n++) {
        snprintf(r[n].name, sizeof r[n].name, "%s", m ? "embree_robust" : "embree");
        r[n].kind = RUN_EMBREE;
        r[n].method = m;
        r[n].exact = 0;
    }
#endif
    return n;
}

/* Runs r over lines[0..n-1] into out; returns the hits. */
static long run_lines(fsp_clip_result *out, const runner *r, const kit_poly *k,
                      const emb_poly *E, const fsp_clip_line *lines, long n)
{
    long i, h = 0;
    (void)E;
    switch (r->kind) {
    case RUN_ONE:
        for (i = 0; i < n; i++)
            h += fsp_clip_run(&out[i], (fsp_clip_method)r->method, k->clip, &lines[i],
                              k->scratch);
        return h;
    case RUN_BATCH:
        return (long)fsp_clip_batch(out, (fsp_clip_method)r->method, k->clip, lines, (size_t)n,
                                    k->scratch);
    case RUN_EMBREE:
#ifdef FSP_HAVE_EMBREE
        for (i = 0; i < n; i++)
            h += emb_clip(&out[i], E, r->method, &lines[i]);
#endif
        return h;
    }
    return h;
}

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
    int best; /* report the fastest repeat, not the median */
    int quiet;
    const char *csv, *svg;
    const char *polyhedron, *lines_file;
    const char *method_name; /* NULL: all */
    fsp_clip_desc desc; /* desc.simd from --simd */
} options;

typedef struct row {
    int runner; /* index in the runner table */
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
            "                 [--time-lines N] [--repeats R] [--best]\n"
            "                 [--simd auto|portable|avx2|avx512]\n"
            "                 [--csv FILE] [--svg FILE] [--quiet]\n"
            "       clipbench --polyhedron FILE.obj --lines FILE [--method M|all]\n"
            "                 [--simd auto|portable|avx2|avx512] [--csv FILE]\n"
#ifdef FSP_HAVE_EMBREE
            "rows: the methods, cyrus_beck_simd_batch, walk_batch, embree, embree_robust\n"
#else
            "rows: the methods, cyrus_beck_simd_batch, walk_batch (built without Embree: no "
            "embree rows)\n"
#endif
    );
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

/* ---------------------------------------------------------------------- the plot */

static const char *const colours[MAX_RUNNERS] = { "#d62728", "#ff7f0e", "#2ca02c", "#1f77b4",
                                                  "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                                                  "#bcbd22", "#17becf", "#000000", "#aec7e8" };

/* The line style of each family: T solid, then dashed, then dotted. */
static const char *const dashes[3] = { "", " stroke-dasharray=\"6 4\"",
                                       " stroke-dasharray=\"2 3\"" };

static int write_svg(const char *path, const row *rows, int nrows, const options *o,
                     const runner *run, int nrun)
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
        for (m = 0; m < nrun; m++) {
            int first = 1;
            fprintf(f, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"2\"%s points=\"",
                    colours[m], dashes[fam]);
            for (i = 0; i < nrows; i++)
                if (rows[i].runner == m && rows[i].family == o->families[fam]) {
                    fprintf(f, "%s%.1f,%.1f", first ? "" : " ", X(rows[i].facets),
                            Y(rows[i].ns_line));
                    first = 0;
                }
            fprintf(f, "\"/>\n");
        }
    for (m = 0; m < nrun; m++) {
        double y = T + 16 + 20 * m;
        fprintf(f, "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"%s\" "
                   "stroke-width=\"2\"/>\n",
                W - R + 12, y, W - R + 40, y, colours[m]);
        fprintf(f, "<text x=\"%g\" y=\"%g\">%s</text>\n", W - R + 46, y + 4, run[m].name);
    }
    for (fam = 0; fam < o->nfamilies; fam++) {
        double y = T + 16 + 20 * (nrun + 1 + fam);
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

static void print_row(FILE *f, const row *r, const runner *run)
{
    fprintf(f, "%s,%c,%d,%ld,%ld,%.2f,%.4f,%ld,%.2f\n", run[r->runner].name, r->family,
            r->facets, r->lines, r->hits, r->ns_line, r->ns_line / r->facets, r->mismatches,
            r->speedup);
}

static int sweep(const options *o)
{
    runner run[MAX_RUNNERS];
    const int nrun = make_runners(run);
    row *rows = malloc(sizeof(row) * (size_t)(MAX_SIZES * 3 * MAX_RUNNERS));
    int nrows = 0, fam, si, m, rep, st = TOOL_EXIT_OK;
    long nl = o->lines, nt = o->time_lines < o->lines ? o->time_lines : o->lines;
    long nall = nl + (o->verify ? o->degenerate : 0);
    /* The random lines, then (with --verify) the degenerate set, in one array. */
    fsp_clip_line *lines = malloc(sizeof *lines * (size_t)(nall > 0 ? nall : 1));
    fsp_clip_result *got = malloc(sizeof *got * (size_t)(nall > 0 ? nall : 1));
    fsp_clip_result *want = o->verify ? malloc(sizeof *want * (size_t)(nall > 0 ? nall : 1))
                                      : NULL;
    double *times = malloc(sizeof(double) * (size_t)o->repeats * MAX_RUNNERS);
    tool_out csv;
    FILE *cf = stdout;
    if (!rows || !lines || !got || (o->verify && !want) || !times) {
        tool_error("out of memory");
        return TOOL_EXIT_FAIL;
    }
#ifndef FSP_HAVE_EMBREE
    if (!o->quiet)
        fprintf(stderr, "clipbench: built without Embree (embree3/rtcore.h not found): no "
                        "embree rows\n");
#endif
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
            emb_poly E;
            fsp_diag d;
            kit_rng rng;
            int n = o->sizes[si];
            long hits[MAX_RUNNERS], bad[MAX_RUNNERS], i, nd = 0;
            uint64_t pseed = o->seed * 1000003u + (uint64_t)(fam * 100 + si);
            int got_poly = o->families[fam] == 'T'   ? kit_family_t(&k, n, pseed)
                           : o->families[fam] == 'S' ? kit_family_s(&k, n, pseed)
                                                     : kit_family_e(&k, n, pseed);
            memset(&E, 0, sizeof E);
            if (got_poly != 0 || kit_build_desc(&k, &o->desc, &d) != FSP_OK) {
                tool_error("family %c, %d facets: qhull or fsp_clip_build failed (%s)",
                           o->families[fam], n, d.message);
                st = TOOL_EXIT_FAIL;
                continue;
            }
#ifdef FSP_HAVE_EMBREE
            if (emb_build(&E, &k) != 0) {
                tool_error("family %c, %d facets: Embree's scene failed", o->families[fam], n);
                st = TOOL_EXIT_FAIL;
                kit_free(&k);
                continue;
            }
#endif
            rng.s = pseed ^ 0xC11Bull;
            kit_lines(lines, (int)nl, k.clip, &rng, o->hits, o->segments);
            /* Timing: every repeat runs each row once over the first nt lines, rows
             * interleaved so drift of the machine hits all alike; the median is kept. */
            for (m = 0; m < nrun; m++) {
                hits[m] = 0;
                bad[m] = o->verify ? 0 : -1;
            }
            for (rep = -1; rep < o->repeats; rep++)
                for (m = 0; m < nrun; m++) {
                    double t0 = tool_now();
                    hits[m] = run_lines(got, &run[m], &k, &E, lines, nt);
                    if (rep >= 0)
                        times[m * o->repeats + rep] = (tool_now() - t0) * 1e9 / (double)nt;
                }
            if (o->verify) {
                tool_progress p;
                nd = kit_degenerate_lines(lines + nl, (int)o->degenerate, &k, &rng);
                tool_progress_begin(&p, (int)((nl + nd) / 1000), o->quiet);
                for (i = 0; i < nl + nd; i++) {
                    kit_oracle(&want[i], k.clip, &lines[i]);
                    if (i % 1000 == 0)
                        tool_progress_step(&p, (int)(i / 1000), "oracle");
                }
                tool_progress_end(&p);
                for (m = 0; m < nrun; m++) {
                    long differ[2] = { 0, 0 };
                    double terr = 0;
                    run_lines(got, &run[m], &k, &E, lines, nl + nd);
                    for (hits[m] = 0, i = 0; i < nl + nd; i++) {
                        if (got[i].hit != want[i].hit)
                            differ[i >= nl]++;
                        else if (got[i].hit && i < nl)
                            terr = fmax(terr, fmax(fabs(got[i].t_in - want[i].t_in),
                                                   fabs(got[i].t_out - want[i].t_out)) /
                                                  fmax(1.0, fabs(want[i].t_in)));
                        if (i < nl)
                            hits[m] += got[i].hit;
                        if (kit_mismatch(&got[i], &want[i], k.clip, &lines[i])) {
                            if (bad[m] < 3 && run[m].exact)
                                tool_error("mismatch: %s %c%d line %ld: hit %d t %.17g %.17g, "
                                           "oracle hit %d t %.17g %.17g",
                                           run[m].name, o->families[fam], n, i, got[i].hit,
                                           got[i].t_in, got[i].t_out, want[i].hit,
                                           want[i].t_in, want[i].t_out);
                            bad[m]++;
                        }
                    }
                    /* Embree is float accurate: how far, beside the mismatch count. */
                    if (!run[m].exact && !o->quiet)
                        fprintf(stderr, "clipbench: %s %c%d: hit/miss differ from the oracle "
                                        "on %ld of %ld random and %ld of %ld degenerate lines; "
                                        "largest t error on random hits %.3g (relative to "
                                        "max(1, |t|))\n",
                                run[m].name, o->families[fam], n, differ[0], nl, differ[1], nd,
                                terr);
                }
            }
            for (m = 0; m < nrun; m++) {
                row *r = &rows[nrows++];
                qsort(times + m * o->repeats, (size_t)o->repeats, sizeof(double), tool_cmp_double);
                r->runner = m;
                r->family = o->families[fam];
                r->facets = k.nf;
                r->lines = o->verify ? nl : nt;
                r->hits = hits[m];
                r->mismatches = bad[m];
                r->ns_line = times[m * o->repeats + (o->best ? 0 : o->repeats / 2)];
            }
            for (m = 0; m < nrun; m++) {
                row *r = &rows[nrows - nrun + m];
                r->speedup = rows[nrows - nrun].ns_line / r->ns_line;
                if (o->verify && run[m].exact && r->hits != rows[nrows - nrun].hits)
                    tool_error("hit counts differ between methods");
                print_row(cf, r, run);
                if (cf != stdout)
                    print_row(stdout, r, run);
                /* Embree is not exact: its mismatches are counted, not a failure. */
                if (r->mismatches > 0 && run[m].exact)
                    st = TOOL_EXIT_FAIL;
            }
            fflush(stdout);
#ifdef FSP_HAVE_EMBREE
            emb_free(&E);
#endif
            kit_free(&k);
        }
    if (o->csv && tool_out_commit(&csv) != 0)
        st = TOOL_EXIT_FAIL;
    if (o->svg && write_svg(o->svg, rows, nrows, o, run, nrun) != 0)
        st = TOOL_EXIT_FAIL;
    if (!o->quiet && kit_oracle_exact_calls)
        fprintf(stderr, "clipbench: the oracle settled %ld close queries exactly\n",
                kit_oracle_exact_calls);
    free(rows);
    free(lines);
    free(got);
    free(want);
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
    int *fs = NULL, *fv = NULL, *fl = NULL, *line_no = NULL, st = TOOL_EXIT_FAIL, m, nrun, method;
    void *work = NULL, *scratch = NULL;
    fsp_clip_line *lines = NULL;
    fsp_clip_result *res = NULL;
    runner run[MAX_RUNNERS + 1];
    kit_poly k;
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
        int face = d.index; /* the facet, when the diagnostic names one */
        if (strncmp(d.field, "facet", 5) == 0 && face >= 0 && face < mesh.nfaces) {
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
    /* Every exact row (the methods one line a call, then the batches), or the one asked
     * for; `exact` only on request. */
    nrun = make_runners(run);
    while (nrun > 0 && !run[nrun - 1].exact)
        nrun--;
    snprintf(run[nrun].name, sizeof run[nrun].name, "exact");
    run[nrun].kind = RUN_ONE;
    run[nrun].method = FSP_CLIP_EXACT;
    run[nrun].exact = 1;
    method = -1;
    for (m = 0; o->method_name && m <= nrun; m++)
        if (strcmp(o->method_name, run[m].name) == 0)
            method = m;
    res = malloc(sizeof *res * (size_t)(n > 0 ? n : 1) * (size_t)(nrun + 1));
    if (!res) {
        tool_error("out of memory");
        goto done;
    }
    k.clip = clip;
    k.scratch = scratch;
    for (m = 0; m <= nrun; m++)
        if (method == m || (method < 0 && m < nrun))
            run_lines(res + (size_t)m * (size_t)n, &run[m], &k, NULL, lines, n);
    fprintf(f, "method,line,hit,t_in,t_out,facet_in,facet_out\n");
    for (i = 0; i < n; i++)
        for (m = 0; m <= nrun; m++) {
            const fsp_clip_result *q = res + (size_t)m * (size_t)n + i;
            if (!(method == m || (method < 0 && m < nrun)))
                continue;
            if (q->hit)
                fprintf(f, "%s,%d,1,%.17g,%.17g,%d,%d\n", run[m].name, line_no[i],
                        q->t_in + 0.0, q->t_out + 0.0, q->facet_in,
                        q->facet_out); /* + 0.0: no "-0" */
            else
                fprintf(f, "%s,%d,0,nan,nan,-1,-1\n", run[m].name, line_no[i]);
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
    free(res);
    return st;
}

/* 1 when `name` is a row of --polyhedron: an exact row of the sweep, or exact. */
static int user_method(const char *name)
{
    runner run[MAX_RUNNERS];
    int n = make_runners(run), m;
    for (m = 0; m < n; m++)
        if (run[m].exact && strcmp(name, run[m].name) == 0)
            return 1;
    return strcmp(name, "exact") == 0;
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
        } else if (strcmp(a, "--best") == 0) {
            o.best = 1;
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
            o.method_name = strcmp(val, "all") == 0 ? NULL : val;
            if (o.method_name && !user_method(val)) {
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
    if (o.method_name) {
        tool_error("--method applies to --polyhedron only");
        return TOOL_EXIT_USAGE;
    }
    if (lines_arg && tool_parse_int(lines_arg, 1, 100000000L, &o.lines) != 0) {
        tool_error("--lines: '%s' is not a count 1..100000000", lines_arg);
        return TOOL_EXIT_USAGE;
    }
    return sweep(&o);
}
