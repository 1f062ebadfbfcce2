/* tests/test_clip.c — polyhedron checks and every clipping method against the oracle. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "../bench/kit/clipkit.h"
#include "../src/clip/clip_int.h"

static int sanitized(void)
{
    return getenv("FSP_SANITIZED") != NULL;
}

/* The SIMD paths a test of each path is run on (its cmocka state), as PER_PATH(f) lists
 * it: f_portable, f_avx2, f_avx512; a path the CPU lacks is a cmocka skip. */
static const int path_portable = FSP_CLIP_SIMD_PORTABLE, path_avx2 = FSP_CLIP_SIMD_AVX2,
                 path_avx512 = FSP_CLIP_SIMD_AVX512;
#define PER_PATH(f) \
    { #f "_portable", f, NULL, NULL, (void *)&path_portable }, \
    { #f "_avx2", f, NULL, NULL, (void *)&path_avx2 }, \
    { #f "_avx512", f, NULL, NULL, (void *)&path_avx512 }

/* Whether this CPU runs the SIMD path `path`; says so when it does not. */
static int cpu_has_path(int path)
{
    if ((path == FSP_CLIP_SIMD_AVX2 && !fsp_clip_simd_avx2()) ||
        (path == FSP_CLIP_SIMD_AVX512 && !fsp_clip_simd_avx512())) {
        print_message("the SIMD path %d: this CPU does not have it\n", path);
        return 0;
    }
    return 1;
}

/* The cube [-1, 1]^3: facets -x, +x, -y, +y, -z, +z (0..5), loops counter-clockwise from
 * outside. */
static const double cube_v[24] = { -1, -1, -1, 1, -1, -1, 1, 1, -1, -1, 1, -1,
                                   -1, -1, 1,  1, -1, 1,  1, 1, 1,  -1, 1, 1 };
static const int cube_fs[7] = { 0, 4, 8, 12, 16, 20, 24 };
static const int cube_fv[24] = { 0, 4, 7, 3, 1, 2, 6, 5, 0, 1, 5, 4,
                                 3, 7, 6, 2, 0, 3, 2, 1, 4, 5, 6, 7 };

static void kit_from_arrays(kit_poly *k, const double *v, int nv, const int *fs,
                            const int *fv, int nf, const double *planes)
{
    memset(k, 0, sizeof *k);
    k->nv = nv;
    k->nf = nf;
    k->v = malloc(sizeof(double) * 3 * (size_t)nv);
    memcpy(k->v, v, sizeof(double) * 3 * (size_t)nv);
    k->fstart = malloc(sizeof(int) * ((size_t)nf + 1));
    memcpy(k->fstart, fs, sizeof(int) * ((size_t)nf + 1));
    k->fv = malloc(sizeof(int) * (size_t)fs[nf]);
    memcpy(k->fv, fv, sizeof(int) * (size_t)fs[nf]);
    if (planes) {
        k->planes = malloc(sizeof(double) * 4 * (size_t)nf);
        memcpy(k->planes, planes, sizeof(double) * 4 * (size_t)nf);
    }
}

static void make_cube(kit_poly *k)
{
    fsp_diag d;
    kit_from_arrays(k, cube_v, 8, cube_fs, cube_fv, 6, NULL);
    assert_ok(kit_build(k, &d), &d);
}

static fsp_clip_line line_of(double px, double py, double pz, double sx, double sy, double sz,
                             double t0, double t1)
{
    fsp_clip_line L;
    L.p[0] = px;
    L.p[1] = py;
    L.p[2] = pz;
    L.s[0] = sx;
    L.s[1] = sy;
    L.s[2] = sz;
    L.t0 = t0;
    L.t1 = t1;
    return L;
}

/* Runs every method on L and checks the expected answer by hand; facets -2: any. */
static void expect_all(const kit_poly *k, const fsp_clip_line *L, int hit, double tin,
                       double tout, int fin, int fout)
{
    int m;
    for (m = 0; m < FSP_CLIP_METHOD_COUNT; m++) {
        fsp_clip_result r, o;
        test_poison(&r, sizeof r);
        if (fsp_clip_run(&r, (fsp_clip_method)m, k->clip, L, k->scratch) != hit)
            fail_msg("%s: hit %d, want %d (line %g %g %g + t %g %g %g)",
                     fsp_clip_method_name((fsp_clip_method)m), r.hit, hit, L->p[0], L->p[1],
                     L->p[2], L->s[0], L->s[1], L->s[2]);
        assert_int_equal(r.hit, hit);
        if (hit) {
            assert_near(r.t_in, tin, 1e-12);
            assert_near(r.t_out, tout, 1e-12);
            if (fin != -2)
                assert_int_equal(r.facet_in, fin);
            if (fout != -2)
                assert_int_equal(r.facet_out, fout);
        } else {
            assert_int_equal(r.facet_in, -1);
            assert_int_equal(r.facet_out, -1);
        }
        kit_oracle(&o, k->clip, L);
        if (kit_mismatch(&r, &o, k->clip, L))
            fail_msg("method %s disagrees with the oracle",
                     fsp_clip_method_name((fsp_clip_method)m));
    }
}

static void cube_answers_are_the_hand_computed_ones(void **state)
{
    kit_poly k;
    fsp_clip_line L;
    (void)state;
    make_cube(&k);
    assert_int_equal(fsp_clip_facets(k.clip), 6);
    L = line_of(-5, 0.25, -0.5, 1, 0, 0, -INFINITY, INFINITY); /* through -x and +x */
    expect_all(&k, &L, 1, 4, 6, 0, 1);
    L = line_of(0.5, 0.5, 7, 0, 0, -2, -INFINITY, INFINITY); /* down: enters +z at t = 3 */
    expect_all(&k, &L, 1, 3, 4, 5, 4);
    L = line_of(-5, 1, 0, 1, 0, 0, -INFINITY, INFINITY); /* inside the plane y = 1 */
    expect_all(&k, &L, 1, 4, 6, 0, 1);
    L = line_of(-5, 1, 1, 1, 0, 0, -INFINITY, INFINITY); /* along the edge y = z = 1 */
    expect_all(&k, &L, 1, 4, 6, 0, 1);
    L = line_of(1, 1, 1, 1, 1, -1, -INFINITY, INFINITY); /* touches only the vertex */
    expect_all(&k, &L, 1, 0, 0, -2, -2);
    L = line_of(2, 0, 0, -1, 0, 1, -INFINITY, INFINITY); /* touches only the edge x=1,z=1 */
    expect_all(&k, &L, 1, 1, 1, -2, -2);
    L = line_of(-5, 1.0000000001, 0, 1, 0, 0, -INFINITY, INFINITY); /* just outside y = 1 */
    expect_all(&k, &L, 0, 0, 0, -1, -1);
    L = line_of(-5, 3, 0, 1, 0.1, 0, -INFINITY, INFINITY);
    expect_all(&k, &L, 0, 0, 0, -1, -1);
    L = line_of(0, 0, 0, 1, 0, 0, -0.5, 0.5); /* a segment inside */
    expect_all(&k, &L, 1, -0.5, 0.5, -1, -1);
    L = line_of(-3, 0, 0, 1, 0, 0, 0, 2); /* a segment that ends on the -x face */
    expect_all(&k, &L, 1, 2, 2, 0, -1);
    L = line_of(-3, 0, 0, 1, 0, 0, 0, 1.999999999); /* ... and one that stops short */
    expect_all(&k, &L, 0, 0, 0, -1, -1);
    L = line_of(0.5, 0.5, 0.5, 0, 1, 0, 0.25, 0.25); /* zero length, inside */
    expect_all(&k, &L, 1, 0.25, 0.25, -1, -1);
    L = line_of(0.5, 0.5, 0.5, 0, 1, 0, 0.75, 0.75); /* zero length, outside */
    expect_all(&k, &L, 0, 0, 0, -1, -1);
    L = line_of(0.5, 0.5, 0.5, 0, 0, 0, -1, 1); /* s = 0: the point */
    expect_all(&k, &L, 1, -1, 1, -1, -1);
    L = line_of(0, 0, -1e15, 0, 0, 1, 0, 2e15); /* huge */
    expect_all(&k, &L, 1, 1e15 - 1, 1e15 + 1, 4, 5);
    kit_free(&k);
}

static void tetrahedron_answers_are_the_hand_computed_ones(void **state)
{
    static const double v[12] = { 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1 };
    static const int fs[5] = { 0, 3, 6, 9, 12 };
    static const int fv[12] = { 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3 };
    kit_poly k;
    fsp_clip_line L;
    fsp_diag d;
    (void)state;
    kit_from_arrays(&k, v, 4, fs, fv, 4, NULL);
    assert_ok(kit_build(&k, &d), &d);
    /* up through z = 0 at t = 1, out through x + y + z = 1 at z = 0.8 */
    L = line_of(0.1, 0.1, -1, 0, 0, 1, -INFINITY, INFINITY);
    expect_all(&k, &L, 1, 1, 1.8, 0, 3);
    L = line_of(0.6, 0.6, -1, 0, 0, 1, -INFINITY, INFINITY);
    expect_all(&k, &L, 0, 0, 0, -1, -1);
    L = line_of(0, 0, -1, 0, 0, 1, -INFINITY, INFINITY); /* along the edge x = y = 0 */
    expect_all(&k, &L, 1, 1, 2, -2, -2);
    kit_free(&k);
}

static void dodecahedron_from_qhull_has_twelve_pentagons(void **state)
{
    const double phi = (1 + sqrt(5.0)) / 2, iphi = 1 / phi;
    double pts[60];
    int i, n = 0, a, b, c, f;
    kit_poly k;
    fsp_diag d;
    fsp_clip_line L;
    (void)state;
    for (a = -1; a <= 1; a += 2)
        for (b = -1; b <= 1; b += 2) {
            for (c = -1; c <= 1; c += 2) {
                pts[n++] = a;
                pts[n++] = b;
                pts[n++] = c;
            }
            pts[n++] = 0; pts[n++] = a * iphi; pts[n++] = b * phi;
            pts[n++] = a * iphi; pts[n++] = b * phi; pts[n++] = 0;
            pts[n++] = a * phi; pts[n++] = 0; pts[n++] = b * iphi;
        }
    assert_int_equal(n, 60);
    assert_int_equal(kit_hull(&k, pts, 20, 0), 0);
    assert_int_equal(k.nf, 12);
    for (f = 0; f < 12; f++)
        assert_int_equal(k.fstart[f + 1] - k.fstart[f], 5);
    assert_ok(kit_build(&k, &d), &d);
    /* The z axis leaves through the midpoint (0, 0, phi) of the edge at z = phi. */
    L = line_of(0, 0, 0, 0, 0, 1, -INFINITY, INFINITY);
    expect_all(&k, &L, 1, -phi, phi, -2, -2);
    L = line_of(0, 0, 0, 1, 0, 0, -INFINITY, INFINITY);
    expect_all(&k, &L, 1, -phi, phi, -2, -2);
    /* The vertex (1, 1, 1) at distance sqrt(3): the diagonal passes through it. */
    L = line_of(0, 0, 0, 1, 1, 1, -INFINITY, INFINITY);
    expect_all(&k, &L, 1, -1, 1, -2, -2);
    for (i = 0; i < 12; i++) { /* every plane at the inradius */
        double q[4];
        fsp_clip_plane(q, k.clip, i);
        assert_near(sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]), 1, 1e-15);
        assert_near(q[3], phi / sqrt(3 - phi), 1e-12); /* the inradius for edge 2 / phi */
    }
    kit_free(&k);
}

/* Line set `set` of the tests on k into lines[0..n-1]: 0 random lines, 1 random segments
 * (kit_lines, the mixed hits), 2 the degenerate set (up to n lines). Returns the count. */
static int line_set(fsp_clip_line *lines, int n, const kit_poly *k, kit_rng *r, int set)
{
    if (set < 2) {
        kit_lines(lines, n, k->clip, r, KIT_MIXED, set);
        return n;
    }
    return kit_degenerate_lines(lines, n, k, r);
}

/* All methods, many random lines and the degenerate set, against the oracle. */
static void check_family(kit_poly *k, const char *what, int nlines, uint64_t seed)
{
    fsp_clip_line *lines = malloc(sizeof *lines * (size_t)nlines);
    fsp_clip_result *want = malloc(sizeof *want * (size_t)nlines); /* the last set's oracle */
    int set, i, m, bad = 0;
    kit_rng r;
    r.s = seed;
    for (set = 0; set < 3; set++) {
        if (set < 2)
            kit_lines(lines, nlines, k->clip, &r, KIT_MIXED, set);
        else
            kit_degenerate_lines(lines, nlines, k, &r);
        for (i = 0; i < nlines; i++) {
            fsp_clip_result o, g;
            kit_oracle(&o, k->clip, &lines[i]);
            want[i] = o;
            for (m = 0; m < FSP_CLIP_METHOD_COUNT; m++) {
                int why;
                fsp_clip_run(&g, (fsp_clip_method)m, k->clip, &lines[i], k->scratch);
                why = kit_mismatch(&g, &o, k->clip, &lines[i]);
                if (why && bad++ < 5)
                    print_error("%s set %d line %d: %s differs (%d): hit %d/%d t %.17g..%.17g "
                                "oracle %.17g..%.17g\n",
                                what, set, i, fsp_clip_method_name((fsp_clip_method)m), why,
                                g.hit, o.hit, g.t_in, g.t_out, o.t_in, o.t_out);
            }
        }
    }
    /* The batch of every method over the last set, as one call. */
    {
        fsp_clip_result *g = malloc(sizeof *g * (size_t)nlines);
        for (m = 0; m < FSP_CLIP_METHOD_COUNT; m++) {
            size_t hits, nhit = 0;
            test_poison(g, sizeof *g * (size_t)nlines);
            hits = fsp_clip_batch(g, (fsp_clip_method)m, k->clip, lines, (size_t)nlines,
                                  k->scratch);
            for (i = 0; i < nlines; i++) {
                nhit += (size_t)want[i].hit;
                if (kit_mismatch(&g[i], &want[i], k->clip, &lines[i]) && bad++ < 5)
                    print_error("%s batch line %d: %s differs: hit %d/%d\n", what, i,
                                fsp_clip_method_name((fsp_clip_method)m), g[i].hit,
                                want[i].hit);
            }
            assert_int_equal(hits, nhit);
        }
        free(g);
    }
    free(want);
    free(lines);
    assert_int_equal(bad, 0);
}

static void methods_agree_with_the_oracle_on_the_cube(void **state)
{
    kit_poly k;
    (void)state;
    make_cube(&k);
    check_family(&k, "cube", sanitized() ? 300 : 3000, 11);
    kit_free(&k);
}

static void methods_agree_with_the_oracle_on_every_family(void **state)
{
    static const int sizes[] = { 4, 8, 16, 64, 256, 1024 };
    int i, fam;
    (void)state;
    for (fam = 0; fam < 3; fam++)
        for (i = 0; i < 6; i++) {
            kit_poly k;
            fsp_diag d;
            char what[32];
            int n = sizes[i];
            if (sanitized() && n > 256)
                continue;
            assert_int_equal(fam == 0   ? kit_family_t(&k, n, 100 + (uint64_t)i)
                             : fam == 1 ? kit_family_s(&k, n, 100 + (uint64_t)i)
                                        : kit_family_e(&k, n, 100 + (uint64_t)i),
                             0);
            assert_int_equal(k.nf, n);
            assert_ok(kit_build(&k, &d), &d);
            snprintf(what, sizeof what, "%c%d", "TSE"[fam], n);
            check_family(&k, what, sanitized() ? 100 : (n > 256 ? 300 : 1000),
                         (uint64_t)(7 * i + fam));
            kit_free(&k);
        }
}

/* Far from round: hulls of points on a flat ellipsoid and on a needle, triangulated and
 * with qhull's merged polygons. The walk starts where the line meets the bounding sphere,
 * far from where it meets such a polyhedron, and the direction map has cells (whole cube
 * faces, for the flat one) no vertex falls in; every method must still agree. */
static void methods_agree_with_the_oracle_on_flat_and_long_hulls(void **state)
{
    static const double axes[2][3] = { { 1.4, 0.35, 0.04 }, { 0.06, 1.45, 0.08 } };
    double pts[3 * 600];
    int shape, tri, i, n = sanitized() ? 150 : 600;
    (void)state;
    for (shape = 0; shape < 2; shape++)
        for (tri = 0; tri < 2; tri++) {
            kit_poly k;
            fsp_diag d;
            kit_rng r;
            char what[32];
            r.s = 4242 + (uint64_t)(2 * shape + tri);
            for (i = 0; i < n; i++) {
                double u[3];
                int j;
                kit_sphere(&r, u);
                for (j = 0; j < 3; j++)
                    pts[3 * i + j] = axes[shape][j] * u[j];
            }
            assert_int_equal(kit_hull(&k, pts, n, tri), 0);
            assert_ok(kit_build(&k, &d), &d);
            snprintf(what, sizeof what, "%s %s", shape ? "needle" : "flat",
                     tri ? "triangles" : "polygons");
            check_family(&k, what, sanitized() ? 150 : 1500, 31 + (uint64_t)(2 * shape + tri));
            kit_free(&k);
        }
}

/* Planes given by the caller are the polyhedron; its loops only say which facets meet.
 * With every plane moved by up to 3e-10 (inside the build's tolerance of 1e-9 x size, so
 * the vertices lie that far off their planes and the planes round a vertex no longer meet
 * in one point), the methods that follow the loops' adjacency (dual-plane, walk) keep the
 * polyhedron's margin and must agree with the oracle, which reads only the planes, on
 * random and degenerate lines (through vertices, along edges). */
static void methods_agree_with_the_oracle_when_vertices_lie_off_the_planes(void **state)
{
    int fam;
    (void)state;
    for (fam = 0; fam < 2; fam++) {
        kit_poly k;
        fsp_diag d;
        kit_rng r;
        int f;
        r.s = 5150 + (uint64_t)fam;
        assert_int_equal(fam ? kit_family_s(&k, 64, 515) : kit_family_t(&k, 256, 514), 0);
        for (f = 0; f < k.nf; f++)
            k.planes[4 * f + 3] += kit_uniform(&r, -3e-10, 3e-10);
        assert_ok(kit_build(&k, &d), &d);
        check_family(&k, fam ? "S64 moved planes" : "T256 moved planes",
                     sanitized() ? 150 : 1500, 88 + (uint64_t)fam);
        kit_free(&k);
    }
}

/* Neighbouring facets in one plane, as a mesh's triangles split a box's faces and a
 * cylinder's sides and caps (qhull's triangulated hulls of the cube's corners and of 64
 * points round each of two circles): the walk's plane tests cannot tell a shared edge of
 * two coplanar facets, so where an eighth of the edges or more are such fsp_clip_walk runs
 * the SIMD Cyrus–Beck, and where fewer the lines it cannot decide at one; every method,
 * batches included, must agree with the oracle. */
static void methods_agree_with_the_oracle_on_coplanar_neighbours(void **state)
{
    double pts[3 * 128];
    int shape, i, n;
    (void)state;
    for (shape = 0; shape < 2; shape++) {
        kit_poly k;
        fsp_diag d;
        if (shape == 0)
            for (n = 0; n < 8; n++) {
                pts[3 * n] = n & 1 ? 1 : -1;
                pts[3 * n + 1] = n & 2 ? 1 : -1;
                pts[3 * n + 2] = n & 4 ? 1 : -1;
            }
        else
            for (n = 0, i = 0; i < 64; i++) {
                const double a = 6.283185307179586 * i / 64;
                int z;
                for (z = 0; z < 2; z++, n++) {
                    pts[3 * n] = cos(a);
                    pts[3 * n + 1] = sin(a);
                    pts[3 * n + 2] = z ? 1 : -1;
                }
            }
        assert_int_equal(kit_hull(&k, pts, n, 1), 0);
        assert_true(k.nf == (shape ? 252 : 12)); /* every face split into triangles */
        assert_ok(kit_build(&k, &d), &d);
        check_family(&k, shape ? "triangulated cylinder" : "triangulated cube",
                     sanitized() ? 150 : 1500, 66 + (uint64_t)shape);
        kit_free(&k);
    }
    /* A cube with one face split into two triangles: a single flat edge, so the walk runs
     * and hands only the lines it cannot decide there to the SIMD Cyrus–Beck. */
    {
        static const int fs[8] = { 0, 4, 8, 12, 16, 20, 23, 26 };
        static const int fv[26] = { 0, 4, 7, 3, 1, 2, 6, 5, 0, 1, 5, 4, 3,
                                    7, 6, 2, 0, 3, 2, 1, 4, 5, 6, 4, 6, 7 };
        kit_poly k;
        fsp_diag d;
        kit_from_arrays(&k, cube_v, 8, fs, fv, 7, NULL);
        assert_ok(kit_build(&k, &d), &d);
        check_family(&k, "cube with a face split", sanitized() ? 150 : 1500, 68);
        kit_free(&k);
    }
}

/* A polyhedron need not hold the centre of its box, round which the walk's direction map
 * is laid out: the corner tetrahedron (0,0,0), (1,0,0), (0,1,0), (0,0,1), whose box centre
 * (1/2, 1/2, 1/2) lies outside it, and the hull of those corners and of points over its
 * slanted face, raised along (1,1,1) by up to 0.2 (many facets, nearly the same box, the
 * surface still below the box centre). The map's cells are then refined from rays that do not
 * start inside, and the walk's starts may face away from the line; every method must
 * still agree with the oracle. */
static void methods_agree_with_the_oracle_where_the_box_centre_is_outside(void **state)
{
    double pts[3 * 400];
    int shape, n;
    (void)state;
    for (shape = 0; shape < 2; shape++) {
        kit_poly k;
        fsp_diag d;
        kit_rng r;
        r.s = 9090 + (uint64_t)shape;
        memset(pts, 0, sizeof pts);
        pts[3] = pts[7] = pts[11] = 1; /* the origin and the three unit points */
        n = 4;
        if (shape)
            for (; n < 400; n++) { /* over the face x + y + z = 1 */
                double a = kit_uniform(&r, 0, 1), b = kit_uniform(&r, 0, 1), c, h;
                if (a + b > 1) {
                    a = 1 - a;
                    b = 1 - b;
                }
                c = 1 - a - b;
                h = 0.2 * 27 * a * b * c / sqrt(3.0);
                pts[3 * n] = a + h;
                pts[3 * n + 1] = b + h;
                pts[3 * n + 2] = c + h;
            }
        assert_int_equal(kit_hull(&k, pts, n, 1), 0);
        assert_ok(kit_build(&k, &d), &d);
        check_family(&k, shape ? "corner hull" : "corner tetrahedron", sanitized() ? 150 : 1500,
                     77 + (uint64_t)shape);
        kit_free(&k);
    }
}

/* The one-pass SIMD path (AVX-512 where the CPU has it) picks entry or exit by the sign
 * bit of b = n . s, so b = -0 and b = +0 must both act as a parallel plane: no
 * constraint when p is inside it, a miss when p is outside, the exact path when p lies in
 * it. Axis-parallel lines with every sign of zero in s give exactly such b on the cube; the
 * answers are those of the cube's slab intervals, and the oracle agrees. */
static void simd_treats_signed_zero_parallel_planes_like_the_oracle(void **state)
{
    static const double zs[2] = { 0.0, -0.0 }, off[5] = { -2, -1, 0.5, 1, 2 };
    static const double ends[3][2] = { { -INFINITY, INFINITY }, { 0, 10 }, { -10, -9 } };
    kit_poly k;
    int a, za, zb, sg, i, j, e, n = 0;
    (void)state;
    make_cube(&k);
    for (a = 0; a < 3; a++)              /* the axis of the line */
        for (za = 0; za < 2; za++)
            for (zb = 0; zb < 2; zb++)
                for (sg = -1; sg <= 1; sg += 2)
                    for (i = 0; i < 5; i++)
                        for (j = 0; j < 5; j++)
                            for (e = 0; e < 3; e++) {
                                fsp_clip_line L;
                                fsp_clip_result r, o;
                                int b1 = (a + 1) % 3, b2 = (a + 2) % 3, inside, want;
                                double t_in, t_out;
                                L.p[a] = -5.0 * sg;
                                L.p[b1] = off[i];
                                L.p[b2] = off[j];
                                L.s[a] = sg;
                                L.s[b1] = zs[za];
                                L.s[b2] = zs[zb];
                                L.t0 = ends[e][0];
                                L.t1 = ends[e][1];
                                /* |p_b| <= 1 on both other axes; the cube is t in [4, 6] */
                                inside = fabs(off[i]) <= 1 && fabs(off[j]) <= 1;
                                t_in = fmax(4, L.t0);
                                t_out = fmin(6, L.t1);
                                want = inside && t_in <= t_out;
                                test_poison(&r, sizeof r);
                                assert_int_equal(fsp_clip_cyrus_beck_simd(&r, k.clip, &L), want);
                                assert_int_equal(r.hit, want);
                                if (want) {
                                    assert_near(r.t_in, t_in, 1e-12);
                                    assert_near(r.t_out, t_out, 1e-12);
                                } else {
                                    assert_int_equal(r.facet_in, -1);
                                    assert_int_equal(r.facet_out, -1);
                                    assert_true(r.t_in == 0 && r.t_out == 0);
                                }
                                kit_oracle(&o, k.clip, &L);
                                assert_int_equal(kit_mismatch(&r, &o, k.clip, &L), 0);
                                n++;
                            }
    assert_int_equal(n, 3 * 2 * 2 * 2 * 5 * 5 * 3);
    kit_free(&k);
}

/* The SIMD method on every path this CPU has (portable, AVX2, AVX-512, each asked for
 * through fsp_clip_desc) and every size around the block sizes (four or eight planes a
 * block, the AVX-512 path's two register blocks up to 16, padding included: N = 4 .. 40),
 * random lines, segments and the degenerate set, against the oracle. */
static void simd_agrees_with_the_oracle_on_every_path_and_block_size(void **state)
{
    static const int sizes[] = { 4, 6, 8, 10, 14, 16, 18, 24, 30, 32, 40 };
    int i, fam, set, path, bad = 0, tested = 0;
    path = *(const int *)*state;
    if (!cpu_has_path(path))
        skip();
    {
        fsp_clip_desc desc = { 0, (fsp_clip_simd)path };
        for (fam = 0; fam < 2; fam++)
            for (i = 0; i < (int)(sizeof sizes / sizeof sizes[0]); i++) {
                kit_poly k;
                fsp_diag d;
                kit_rng r;
                int n = sizes[i], nl = sanitized() ? 200 : 2000, l;
                fsp_clip_line *lines = malloc(sizeof *lines * (size_t)nl);
                if ((fam ? kit_family_s(&k, n, 500 + (uint64_t)i)
                         : kit_family_t(&k, n, 500 + (uint64_t)i)) != 0) {
                    free(lines); /* qhull gives no S polyhedron of some sizes */
                    continue;
                }
                assert_ok(kit_build_desc(&k, &desc, &d), &d);
                assert_int_equal(fsp_clip_simd_path(k.clip), path);
                r.s = 900 + (uint64_t)(i + 20 * fam);
                for (set = 0; set < 3; set++) {
                    nl = line_set(lines, nl, &k, &r, set);
                    for (l = 0; l < nl; l++) {
                        fsp_clip_result g, o;
                        test_poison(&g, sizeof g);
                        fsp_clip_cyrus_beck_simd(&g, k.clip, &lines[l]);
                        kit_oracle(&o, k.clip, &lines[l]);
                        tested++;
                        if (kit_mismatch(&g, &o, k.clip, &lines[l]) && bad++ < 5)
                            print_error("path %d %c%d set %d line %d: hit %d/%d t "
                                        "%.17g..%.17g oracle %.17g..%.17g\n",
                                        path, fam ? 'S' : 'T', k.nf, set, l, g.hit, o.hit,
                                        g.t_in, g.t_out, o.t_in, o.t_out);
                    }
                }
                free(lines);
                kit_free(&k);
            }
    }
    assert_true(tested > 0);
    assert_int_equal(bad, 0);
}

/* fsp_clip_batch's Cyrus–Beck across lines on every path the CPU has: facet counts up to
 * FSP_CLIP_BATCH_ACROSS and just above, line counts that leave a partial group of lanes
 * (and a batch of one line, and none), random lines, segments and the degenerate set,
 * against the oracle; every result written (poisoned first), the hits counted. */
static void batch_agrees_with_the_oracle_on_every_path_and_group(void **state)
{
    static const int sizes[] = { 4, 8, 16, 30, 64, 66 };
    static const int counts[] = { 0, 1, 7, 2003 };
    int i, fam, set, path, c, bad = 0, tested = 0;
    path = *(const int *)*state;
    if (!cpu_has_path(path))
        skip();
    {
        fsp_clip_desc desc = { 0, (fsp_clip_simd)path };
        for (fam = 0; fam < 2; fam++)
            for (i = 0; i < (int)(sizeof sizes / sizeof sizes[0]); i++) {
                kit_poly k;
                fsp_diag d;
                kit_rng r;
                const int n = sizes[i], nmax = sanitized() ? 203 : 2003;
                fsp_clip_line *lines = malloc(sizeof *lines * (size_t)nmax);
                fsp_clip_result *g = malloc(sizeof *g * (size_t)nmax);
                if ((fam ? kit_family_s(&k, n, 700 + (uint64_t)i)
                         : kit_family_t(&k, n, 700 + (uint64_t)i)) != 0) {
                    free(lines);
                    free(g);
                    continue;
                }
                assert_ok(kit_build_desc(&k, &desc, &d), &d);
                r.s = 1900 + (uint64_t)(i + 20 * fam);
                for (set = 0; set < 3; set++)
                    for (c = 0; c < 4; c++) {
                        int nl = counts[c] < nmax ? counts[c] : nmax, l;
                        size_t hits, want = 0;
                        nl = line_set(lines, nl, &k, &r, set);
                        test_poison(g, sizeof *g * (size_t)nmax);
                        hits = fsp_clip_batch(g, FSP_CLIP_CYRUS_BECK_SIMD, k.clip, lines,
                                              (size_t)nl, k.scratch);
                        for (l = 0; l < nl; l++) {
                            fsp_clip_result o;
                            kit_oracle(&o, k.clip, &lines[l]);
                            want += (size_t)o.hit;
                            tested++;
                            if (kit_mismatch(&g[l], &o, k.clip, &lines[l]) && bad++ < 5)
                                print_error("path %d %c%d set %d line %d of %d: hit %d/%d t "
                                            "%.17g..%.17g oracle %.17g..%.17g\n",
                                            path, fam ? 'S' : 'T', k.nf, set, l, nl, g[l].hit,
                                            o.hit, g[l].t_in, g[l].t_out, o.t_in, o.t_out);
                        }
                        assert_int_equal(hits, want);
                    }
                free(lines);
                free(g);
                kit_free(&k);
            }
    }
    assert_true(tested > 0);
    assert_int_equal(bad, 0);
}

/* On the AVX2 path up to 16 facets, fsp_clip_batch's kernel across lines computes what the
 * one-line kernel computes for each line (the same a, b and t of every plane, the same
 * certificate), so its answers are the one-line method's bit for bit: random lines,
 * segments and the degenerate set, batches that end in a partial group; both against the
 * oracle too. */
static void avx2_batch_gives_the_one_line_answers_bit_for_bit(void **state)
{
    static const int sizes[] = { 4, 6, 8, 12, 16 };
    fsp_clip_desc desc = { 0, FSP_CLIP_SIMD_AVX2 };
    int i, fam, set, bad = 0, tested = 0;
    (void)state;
    if (!cpu_has_path(FSP_CLIP_SIMD_AVX2)) {
        print_message("skip: this CPU (or build) has no AVX2 path\n");
        skip();
    }
    for (fam = 0; fam < 2; fam++)
        for (i = 0; i < (int)(sizeof sizes / sizeof sizes[0]); i++) {
            kit_poly k;
            fsp_diag d;
            kit_rng r;
            const int nmax = sanitized() ? 203 : 1003;
            fsp_clip_line *lines = malloc(sizeof *lines * (size_t)nmax);
            fsp_clip_result *g = malloc(sizeof *g * (size_t)nmax);
            if ((fam ? kit_family_s(&k, sizes[i], 300 + (uint64_t)i)
                     : kit_family_t(&k, sizes[i], 300 + (uint64_t)i)) != 0) {
                free(lines);
                free(g);
                continue;
            }
            assert_ok(kit_build_desc(&k, &desc, &d), &d);
            assert_int_equal(fsp_clip_simd_path(k.clip), FSP_CLIP_SIMD_AVX2);
            r.s = 2900 + (uint64_t)(i + 20 * fam);
            for (set = 0; set < 3; set++) {
                int nl = nmax, l;
                nl = line_set(lines, nl, &k, &r, set);
                test_poison(g, sizeof *g * (size_t)nmax);
                fsp_clip_batch(g, FSP_CLIP_CYRUS_BECK_SIMD, k.clip, lines, (size_t)nl, NULL);
                for (l = 0; l < nl; l++) {
                    fsp_clip_result one, o;
                    test_poison(&one, sizeof one);
                    fsp_clip_cyrus_beck_simd(&one, k.clip, &lines[l]);
                    kit_oracle(&o, k.clip, &lines[l]);
                    tested++;
                    if ((g[l].hit != one.hit || memcmp(&g[l].t_in, &one.t_in, sizeof one.t_in) ||
                         memcmp(&g[l].t_out, &one.t_out, sizeof one.t_out) ||
                         g[l].facet_in != one.facet_in || g[l].facet_out != one.facet_out ||
                         kit_mismatch(&g[l], &o, k.clip, &lines[l])) &&
                        bad++ < 5)
                        print_error("%c%d set %d line %d: batch %d %.17g..%.17g f %d %d, "
                                    "one line %d %.17g..%.17g f %d %d\n",
                                    fam ? 'S' : 'T', k.nf, set, l, g[l].hit, g[l].t_in,
                                    g[l].t_out, g[l].facet_in, g[l].facet_out, one.hit,
                                    one.t_in, one.t_out, one.facet_in, one.facet_out);
                }
            }
            free(lines);
            free(g);
            kit_free(&k);
        }
    assert_true(tested > 0);
    assert_int_equal(bad, 0);
}

/* A group of lanes where one line cannot be certified by the kernel across lines and goes
 * alone to the one-line method (and from there, where needed, to the exact path) while the
 * others keep the group's answers, on the cube and every path the CPU has. The others:
 * axis lines through the cube (t in [4, 6], entering -x, leaving +x). The odd one, at every
 * position of batches of 1 to 9 lines (so in full and partial groups, first and second):
 * a line in the plane of facet +x (b = a = 0 there: too close to call; the cube is closed,
 * so it hits, along the facet, for t in [4, 6]); a line starting on facet +x and going in
 * (a = 0 with b = -1: t_in = 0 at +x, t_out = 2 at -x); and the point (0.5, 0, 0) (s = 0:
 * inside, the whole of [t0, t1] = [-1, 3], facets -1). */
static void batch_lane_the_group_cannot_certify_goes_alone_to_the_one_line_method(void **state)
{
    static const double odd_want[3][4] = { { 4, 6, 1, 1 }, { 0, 2, 1, 0 }, { -1, 3, -1, -1 } };
    int path, odd, n, at, l, tested = 0;
    path = *(const int *)*state;
    if (!cpu_has_path(path))
        skip();
    {
        fsp_clip_desc desc = { 0, (fsp_clip_simd)path };
        kit_poly k;
        fsp_diag d;
        kit_from_arrays(&k, cube_v, 8, cube_fs, cube_fv, 6, NULL);
        assert_ok(kit_build_desc(&k, &desc, &d), &d);
        for (odd = 0; odd < 3; odd++)
            for (n = 1; n <= 9; n++)
                for (at = 0; at < n; at++) {
                    fsp_clip_line L[9];
                    fsp_clip_result g[9];
                    size_t hits;
                    for (l = 0; l < n; l++)
                        L[l] = line_of(-5, 0.1 * l - 0.4, 0.3 - 0.05 * l, 1, 0, 0, -INFINITY,
                                       INFINITY);
                    L[at] = odd == 0   ? line_of(1, 0.5, -5, 0, 0, 1, -INFINITY, INFINITY)
                            : odd == 1 ? line_of(1, 0.2, 0.3, -1, 0.1, 0.1, -INFINITY,
                                                 INFINITY)
                                       : line_of(0.5, 0, 0, 0, 0, 0, -1, 3);
                    test_poison(g, sizeof g);
                    hits = fsp_clip_batch(g, FSP_CLIP_CYRUS_BECK_SIMD, k.clip, L, (size_t)n,
                                          NULL);
                    assert_int_equal(hits, n);
                    for (l = 0; l < n; l++) {
                        const double *w = l == at ? odd_want[odd] : NULL;
                        fsp_clip_result o;
                        assert_int_equal(g[l].hit, 1);
                        assert_near(g[l].t_in, w ? w[0] : 4, 1e-12);
                        assert_near(g[l].t_out, w ? w[1] : 6, 1e-12);
                        if (!w || odd > 0) { /* along facet +x either facet may enter */
                            assert_int_equal(g[l].facet_in, w ? (int)w[2] : 0);
                            assert_int_equal(g[l].facet_out, w ? (int)w[3] : 1);
                        }
                        kit_oracle(&o, k.clip, &L[l]);
                        assert_int_equal(kit_mismatch(&g[l], &o, k.clip, &L[l]), 0);
                        tested++;
                    }
                }
        kit_free(&k);
    }
    assert_true(tested > 0);
}

/* fsp_clip_batch's kernels across lines first cull, four lines at a time, the lines that
 * stay outside the bounding sphere: their answers are written as misses at once and the
 * others are listed for the kernel; a chunk of 64 lines that culls too few stops the cull
 * for the next chunks, until one tried again culls enough. Batches of 1 to 9 lines and
 * across the chunks, and one of 1300 lines whose first 640 have no sure miss (the cull
 * stops after the first chunk and resumes when a later try culls enough), every line one
 * of six kinds in an order that gives each group every one of its 16 masks:
 * a whole line far from the polyhedron and a segment of a line through its centre whose
 * ends both lie beyond the sphere (sure misses, culled: exactly the miss record), a whole
 * line and a segment through the centre, the point at the centre (s = 0: never culled; it
 * hits) and a point far away (a miss). Every answer agrees with the oracle, on every path
 * the CPU has, and the hits are counted. */
static void batch_culls_only_what_misses_the_bounding_sphere(void **state)
{
    static const int counts[] = { 1, 2, 3, 4, 5, 6, 7, 8, 9, 63, 64, 65, 67, 131, 1300 };
    fsp_clip_line *L;
    fsp_clip_result *g;
    int path = *(const int *)*state, c, l, culled = 0, hits_seen = 0, tested = 0;
    if (!cpu_has_path(path))
        skip();
    L = malloc(sizeof *L * 1300);
    g = malloc(sizeof *g * 1300);
    assert_true(L && g);
    {
        fsp_clip_desc desc = { 0, (fsp_clip_simd)path };
        kit_poly k;
        fsp_diag d;
        kit_rng r;
        double o3[3];
        assert_int_equal(kit_family_t(&k, 16, 41), 0);
        assert_ok(kit_build_desc(&k, &desc, &d), &d);
        /* a point well inside: the vertex centroid */
        o3[0] = o3[1] = o3[2] = 0;
        for (l = 0; l < k.nv; l++) {
            o3[0] += k.v[3 * l] / k.nv;
            o3[1] += k.v[3 * l + 1] / k.nv;
            o3[2] += k.v[3 * l + 2] / k.nv;
        }
        r.s = 77;
        for (c = 0; c < (int)(sizeof counts / sizeof counts[0]); c++) {
            const int n = counts[c];
            size_t hits, want = 0;
            for (l = 0; l < n; l++) {
                /* group l / 4 takes mask (l / 4 + c) mod 16 over "culled" kinds, the rest
                 * picked from the others */
                const int sure_miss = (n < 1300 || l >= 640) && ((l / 4 + c) >> (l % 4)) & 1;
                const int kind = sure_miss ? (int)(kit_next(&r) % 2) : 2 + (int)(kit_next(&r) % 4);
                double u[3];
                kit_sphere(&r, u);
                switch (kind) {
                case 0: { /* passes 10 from the centre: p - o = 10 w, w a unit vector normal to u */
                    const int z = fabs(u[2]) < 0.9;
                    double w[3], m;
                    w[0] = z ? u[1] : 0; /* u x e_z or u x e_x */
                    w[1] = z ? -u[0] : u[2];
                    w[2] = z ? 0 : -u[1];
                    m = 10 / sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
                    L[l] = line_of(o3[0] + m * w[0], o3[1] + m * w[1], o3[2] + m * w[2], u[0],
                                   u[1], u[2], -INFINITY, INFINITY);
                    break;
                }
                case 1: /* through the centre, the segment from 20 to 30 */
                    L[l] = line_of(o3[0], o3[1], o3[2], u[0], u[1], u[2], 20, 30);
                    break;
                case 2:
                    L[l] = line_of(o3[0], o3[1], o3[2], u[0], u[1], u[2], -INFINITY, INFINITY);
                    break;
                case 3:
                    L[l] = line_of(o3[0] - 3 * u[0], o3[1] - 3 * u[1], o3[2] - 3 * u[2], u[0],
                                   u[1], u[2], 0, 6);
                    break;
                case 4:
                    L[l] = line_of(o3[0], o3[1], o3[2], 0, 0, 0, -1, 2);
                    break;
                default:
                    L[l] = line_of(o3[0] + 10, o3[1], o3[2], 0, 0, 0, -1, 2);
                }
            }
            test_poison(g, sizeof *g * (size_t)n);
            hits = fsp_clip_batch(g, FSP_CLIP_CYRUS_BECK_SIMD, k.clip, L, (size_t)n, NULL);
            for (l = 0; l < n; l++) {
                fsp_clip_result o;
                const int sure_miss = (n < 1300 || l >= 640) && ((l / 4 + c) >> (l % 4)) & 1;
                kit_oracle(&o, k.clip, &L[l]);
                want += (size_t)o.hit;
                hits_seen += o.hit;
                assert_int_equal(kit_mismatch(&g[l], &o, k.clip, &L[l]), 0);
                if (sure_miss) {
                    assert_int_equal(g[l].hit, 0);
                    assert_true(g[l].t_in == 0 && g[l].t_out == 0);
                    assert_int_equal(g[l].facet_in, -1);
                    assert_int_equal(g[l].facet_out, -1);
                    culled++;
                }
                tested++;
            }
            assert_int_equal(hits, want);
        }
        kit_free(&k);
    }
    free(L);
    free(g);
    assert_true(tested > 0 && culled > 0 && hits_seen > 0);
}

/* n lines at distance `dist` from the centre c of P's bounding sphere, each a whole line
 * whose closest point to c is at parameter `along` (its base point that far back along
 * the unit direction). */
static void lines_at_distance(fsp_clip_line *L, int n, const fsp_clip_poly *P, double dist,
                              double along, kit_rng *r)
{
    int l;
    for (l = 0; l < n; l++) {
        double u[3], w[3], m;
        kit_sphere(r, u);
        w[0] = fabs(u[2]) < 0.9 ? u[1] : 0;
        w[1] = fabs(u[2]) < 0.9 ? -u[0] : u[2];
        w[2] = fabs(u[2]) < 0.9 ? 0 : -u[1];
        m = dist / sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
        L[l] = line_of(P->c[0] + m * w[0] - along * u[0], P->c[1] + m * w[1] - along * u[1],
                       P->c[2] + m * w[2] - along * u[2], u[0], u[1], u[2], -INFINITY, INFINITY);
    }
}

/* The sphere cull of fsp_clip_batch's kernels across lines (batch.c), watched through its
 * counters (fspi_clip_batch_across): its adaptive rule as batch.c states it — the cull
 * runs on a chunk of 64 lines while the last chunk it ran on removed more than
 * 3 / (nf + 4) of its lines, and after one that removed less the next 15 chunks go uncut
 * — and its slack, which keeps a line the rounding of the test could push out of the
 * sphere in: a relative 1e-6 on the radius and 16 units of rounding of |w|² + tc²|s|², w
 * the base point's offset from the centre and tc the closest point's parameter. Every
 * answer is the oracle's too. */
static void batch_cull_follows_its_rule_and_keeps_its_rounding_slack(void **state)
{
    enum { N = 64 * 33 };
    const int path = *(const int *)*state;
    fsp_clip_desc desc = { 0, (fsp_clip_simd)0 };
    kit_poly k;
    fsp_diag d;
    kit_rng r = { 2022 };
    fsp_clip_line *L;
    fsp_clip_result *g;
    fspi_clip_batch_stats st;
    double rad;
    int l, c;
    if (!cpu_has_path(path))
        skip();
    desc.simd = (fsp_clip_simd)path;
    L = malloc(sizeof *L * N);
    g = malloc(sizeof *g * N);
    assert_true(L && g);
    assert_int_equal(kit_family_t(&k, 16, 41), 0);
    assert_ok(kit_build_desc(&k, &desc, &d), &d);
    assert_int_equal(k.clip->nf, 16);
    rad = k.clip->radius;
#define RUN(n)                                                                              \
    do {                                                                                    \
        memset(&st, 0, sizeof st);                                                          \
        (void)fspi_clip_batch_across(g, k.clip, L, (size_t)(n), &st);                       \
        for (l = 0; l < (n); l++) {                                                         \
            fsp_clip_result o;                                                              \
            kit_oracle(&o, k.clip, &L[l]);                                                  \
            assert_int_equal(kit_mismatch(&g[l], &o, k.clip, &L[l]), 0);                    \
        }                                                                                   \
    } while (0)
    /* every line a sure miss: every chunk culled, every line by the cull */
    lines_at_distance(L, N, k.clip, 3 * rad, 0, &r);
    RUN(N);
    if (st.chunks == 0) { /* a build without the kernels across lines (-DFSP_NO_VECTOR_EXT) */
        print_message("this build has no batch kernels across lines: no cull to watch\n");
        kit_free(&k);
        free(L);
        free(g);
        skip();
    }
    assert_int_equal(st.chunks, 33);
    assert_int_equal(st.culled_chunks, 33);
    assert_int_equal(st.culled_lines, N);
    /* every line through the sphere: the cull runs on chunks 0, 16 and 32 only */
    lines_at_distance(L, N, k.clip, 0.3 * rad, 0, &r);
    RUN(N);
    assert_int_equal(st.chunks, 33);
    assert_int_equal(st.culled_chunks, 3);
    assert_int_equal(st.culled_lines, 0);
    /* 10 sure misses a chunk remove 10 / 64 > 3 / 20: every chunk culled; 9 do not */
    for (c = 9; c <= 10; c++) {
        for (l = 0; l < N; l += 64) {
            lines_at_distance(L + l, c, k.clip, 3 * rad, 0, &r);
            lines_at_distance(L + l + c, 64 - c, k.clip, 0.3 * rad, 0, &r);
        }
        RUN(N);
        assert_int_equal(st.culled_chunks, c == 10 ? 33 : 3);
        assert_int_equal(st.culled_lines, (size_t)(c == 10 ? 33 * 10 : 3 * 9));
    }
    /* Lines outside the sphere by less than the slack stay in (they miss: the oracle says
     * so), beyond it they go: 1e-7 of the radius near the centre (the 1e-6 on the radius),
     * and 1e-4 of it with the closest point 1e6 radii from the base point (the rounding
     * term: 16 units of 1e12 r² is 3.6e-3 r²); lines of the first 64 all sure misses, so
     * the cull runs on every chunk of each test. */
    {
        static const double out[4][3] = { /* distance / r, base point back / r, culled */
            { 1 + 1e-7, 0, 0 }, { 1 + 1e-5, 0, 1 }, { 1 + 1e-4, 1e6, 0 }, { 1 + 1e-2, 1e6, 1 }
        };
        int t;
        for (t = 0; t < 4; t++) {
            lines_at_distance(L, 64, k.clip, 3 * rad, 0, &r);
            lines_at_distance(L + 64, 64, k.clip, out[t][0] * rad, out[t][1] * rad, &r);
            RUN(128);
            print_message("lines %.0e r outside the sphere, %.0e r along: %d of 64 culled\n",
                          out[t][0] - 1, out[t][1], (int)st.culled_lines - 64);
            assert_int_equal(st.culled_chunks, 2);
            assert_int_equal(st.culled_lines, out[t][2] > 0 ? 128 : 64);
        }
    }
#undef RUN
    kit_free(&k);
    free(L);
    free(g);
}

/* fsp_clip_batch's walk from FSP_CLIP_BATCH_WALK_AHEAD facets up runs a pipeline over the
 * lines, the starts of the line eight ahead found and fetched before a line is walked:
 * every line's answer must still be the oracle's, in batches shorter and longer than each
 * stage of the pipeline (2, 4 and 8 lines ahead), for random lines, segments and the
 * degenerate set, on all three families (S: every vertex of degree three; E: long, the
 * starts far from the surface), and the hits counted. */
static void walk_batch_ahead_agrees_with_the_oracle(void **state)
{
    static const int counts[] = { 1, 2, 3, 4, 5, 8, 9, 17, 1500 };
    const int n = FSP_CLIP_BATCH_WALK_AHEAD, nmax = sanitized() ? 150 : 1500;
    int fam, set, c, bad = 0, tested = 0;
    (void)state;
    for (fam = 0; fam < 3; fam++) {
        kit_poly k;
        fsp_diag d;
        kit_rng r;
        fsp_clip_line *lines = malloc(sizeof *lines * (size_t)nmax);
        fsp_clip_result *g = malloc(sizeof *g * (size_t)nmax);
        assert_int_equal(fam == 0   ? kit_family_t(&k, n, 801)
                         : fam == 1 ? kit_family_s(&k, n, 802)
                                    : kit_family_e(&k, n, 803),
                         0);
        assert_ok(kit_build(&k, &d), &d);
        r.s = 2100 + (uint64_t)fam;
        for (set = 0; set < 3; set++)
            for (c = 0; c < (int)(sizeof counts / sizeof counts[0]); c++) {
                int nl = counts[c] < nmax ? counts[c] : nmax, l;
                size_t hits, want = 0;
                nl = line_set(lines, nl, &k, &r, set);
                test_poison(g, sizeof *g * (size_t)nmax);
                hits = fsp_clip_batch(g, FSP_CLIP_WALK, k.clip, lines, (size_t)nl, NULL);
                for (l = 0; l < nl; l++) {
                    fsp_clip_result o;
                    kit_oracle(&o, k.clip, &lines[l]);
                    want += (size_t)o.hit;
                    tested++;
                    if (kit_mismatch(&g[l], &o, k.clip, &lines[l]) && bad++ < 5)
                        print_error("%c%d set %d line %d of %d: hit %d/%d t %.17g..%.17g "
                                    "oracle %.17g..%.17g\n",
                                    "TSE"[fam], k.nf, set, l, nl, g[l].hit, o.hit, g[l].t_in,
                                    g[l].t_out, o.t_in, o.t_out);
                }
                assert_int_equal(hits, want);
            }
        free(lines);
        free(g);
        kit_free(&k);
    }
    assert_true(tested > 0);
    assert_int_equal(bad, 0);
}

/* AUTO takes the widest path the CPU has, a request for a path the CPU lacks the widest
 * below it, and a value outside the enumeration is FSP_E_RANGE naming the field. */
static void simd_path_is_the_widest_the_cpu_has_up_to_the_request(void **state)
{
    const int widest = fsp_clip_simd_avx512() ? FSP_CLIP_SIMD_AVX512
                       : fsp_clip_simd_avx2() ? FSP_CLIP_SIMD_AVX2
                                              : FSP_CLIP_SIMD_PORTABLE;
    kit_poly k;
    fsp_diag d;
    int path;
    (void)state;
    assert_int_equal(kit_family_t(&k, 16, 77), 0);
    assert_ok(kit_build_desc(&k, NULL, &d), &d);
    assert_int_equal(fsp_clip_simd_path(k.clip), widest);
    for (path = FSP_CLIP_SIMD_AUTO; path <= FSP_CLIP_SIMD_AVX512; path++) {
        fsp_clip_desc desc = { 0, (fsp_clip_simd)path };
        int want = path == FSP_CLIP_SIMD_AUTO || path > widest ? widest : path;
        assert_ok(kit_build_desc(&k, &desc, &d), &d);
        assert_int_equal(fsp_clip_simd_path(k.clip), want);
    }
    {
        fsp_clip_desc desc = { 0, (fsp_clip_simd)4 };
        assert_int_equal(kit_build_desc(&k, &desc, &d), FSP_E_RANGE);
        assert_string_equal(d.field, "simd");
        desc.simd = (fsp_clip_simd)-1;
        assert_int_equal(kit_build_desc(&k, &desc, &d), FSP_E_RANGE);
    }
    kit_free(&k);
}

static void qhull_merged_coplanar_facets_clip_like_the_cube(void **state)
{
    double pts[3 * 208];
    int i, n = 0;
    kit_poly k;
    fsp_diag d;
    kit_rng r;
    fsp_clip_line L;
    (void)state;
    r.s = 5;
    for (i = 0; i < 8; i++) {
        pts[n++] = cube_v[3 * i];
        pts[n++] = cube_v[3 * i + 1];
        pts[n++] = cube_v[3 * i + 2];
    }
    for (i = 0; i < 200; i++) { /* points on the faces: qhull merges them into six */
        int ax = i % 3;
        pts[n + ax] = (i / 3) % 2 ? 1 : -1;
        pts[n + (ax + 1) % 3] = kit_uniform(&r, -1, 1);
        pts[n + (ax + 2) % 3] = kit_uniform(&r, -1, 1);
        n += 3;
    }
    assert_int_equal(kit_hull(&k, pts, 208, 0), 0);
    assert_int_equal(k.nf, 6);
    assert_ok(kit_build(&k, &d), &d);
    L = line_of(-5, 0.25, -0.5, 1, 0, 0, -INFINITY, INFINITY);
    expect_all(&k, &L, 1, 4, 6, -2, -2);
    check_family(&k, "merged cube", sanitized() ? 100 : 1000, 3);
    kit_free(&k);
}

/* ------------------------------------------------------------ bad polyhedra */

static fsp_result build_arrays(const double *v, int nv, const int *fs, const int *fv, int nf,
                               const double *planes, fsp_diag *d)
{
    static unsigned char work[1 << 16];
    fsp_polyhedron p;
    fsp_clip_poly *out = (fsp_clip_poly *)(void *)&p, *was = out;
    fsp_result r;
    p.vertices = v;
    p.nvertices = nv;
    p.facet_start = fs;
    p.facet_vertices = fv;
    p.nfacets = nf;
    p.planes = planes;
    assert_true(fsp_clip_workspace_size(nv, nf, fs[nf]) <= sizeof work);
    r = fsp_clip_build(&out, &p, NULL, work, sizeof work, d);
    if (r != FSP_OK)
        assert_ptr_equal(out, was); /* untouched on failure */
    return r;
}

static void open_polyhedron_is_not_closed(void **state)
{
    fsp_diag d;
    int fs[6];
    (void)state;
    memcpy(fs, cube_fs, sizeof fs);
    assert_result(build_arrays(cube_v, 8, fs, cube_fv, 5, NULL, &d), FSP_E_NOT_CLOSED, &d);
    assert_non_null(strstr(d.message, "no opposite"));
}

static void dented_cube_is_not_convex(void **state)
{
    /* The cube's faces as triangles, with vertex 6 = (1, 1, 1) pushed inside. */
    double v[24];
    int fs[13], fv[36], f;
    fsp_diag d;
    (void)state;
    memcpy(v, cube_v, sizeof v);
    v[18] = v[19] = v[20] = 0.5;
    for (f = 0; f < 6; f++) {
        const int *q = cube_fv + 4 * f;
        int t[6] = { q[0], q[1], q[2], q[0], q[2], q[3] }, j;
        for (j = 0; j < 6; j++)
            fv[6 * f + j] = t[j];
    }
    for (f = 0; f <= 12; f++)
        fs[f] = 3 * f;
    assert_result(build_arrays(v, 8, fs, fv, 12, NULL, &d), FSP_E_NOT_CONVEX, &d);
    v[18] = v[19] = v[20] = 1; /* the same triangles undented are fine */
    assert_ok(build_arrays(v, 8, fs, fv, 12, NULL, &d), &d);
}

static void inward_planes_are_an_orientation_error(void **state)
{
    double planes[24];
    int fv[24], f, j;
    fsp_diag d;
    (void)state;
    for (f = 0; f < 6; f++) { /* outward planes, each negated */
        static const double n[6][3] = { { -1, 0, 0 }, { 1, 0, 0 }, { 0, -1, 0 },
                                        { 0, 1, 0 },  { 0, 0, -1 }, { 0, 0, 1 } };
        for (j = 0; j < 3; j++)
            planes[4 * f + j] = n[f][j];
        planes[4 * f + 3] = 1;
    }
    assert_ok(build_arrays(cube_v, 8, cube_fs, cube_fv, 6, planes, &d), &d);
    for (j = 0; j < 4; j++)
        planes[4 * 3 + j] = -planes[4 * 3 + j];
    assert_result(build_arrays(cube_v, 8, cube_fs, cube_fv, 6, planes, &d), FSP_E_ORIENTATION,
                  &d);
    assert_string_equal(d.field, "facet 3"); /* the plane negated */
    assert_int_equal(d.index, 3);
    /* Every loop reversed (planes from the loops): all normals inward. */
    for (f = 0; f < 6; f++)
        for (j = 0; j < 4; j++)
            fv[4 * f + j] = cube_fv[4 * f + 3 - j];
    assert_result(build_arrays(cube_v, 8, cube_fs, fv, 6, NULL, &d), FSP_E_ORIENTATION, &d);
    /* One loop reversed: the winding is inconsistent. */
    memcpy(fv, cube_fv, sizeof fv);
    for (j = 0; j < 4; j++)
        fv[4 + j] = cube_fv[4 + 3 - j];
    assert_result(build_arrays(cube_v, 8, cube_fs, fv, 6, NULL, &d), FSP_E_ORIENTATION, &d);
}

static void bad_data_gives_its_code(void **state)
{
    double v[24];
    int fv[24];
    fsp_diag d;
    static unsigned char small[256];
    fsp_polyhedron p;
    fsp_clip_poly *out = NULL;
    (void)state;
    memcpy(fv, cube_fv, sizeof fv);
    fv[5] = 8;
    assert_result(build_arrays(cube_v, 8, cube_fs, fv, 6, NULL, &d), FSP_E_RANGE, &d);
    memcpy(v, cube_v, sizeof v);
    v[4] = NAN;
    assert_result(build_arrays(v, 8, cube_fs, cube_fv, 6, NULL, &d), FSP_E_NOT_FINITE, &d);
    memcpy(v, cube_v, sizeof v);
    v[20] = 1.25; /* vertex 6 lifted: the faces through it are no longer planar */
    assert_result(build_arrays(v, 8, cube_fs, cube_fv, 6, NULL, &d), FSP_E_DEGENERATE, &d);
    memcpy(fv, cube_fv, sizeof fv);
    fv[1] = fv[0];
    assert_result(build_arrays(cube_v, 8, cube_fs, fv, 6, NULL, &d), FSP_E_DEGENERATE, &d);
    p.vertices = cube_v;
    p.nvertices = 8;
    p.facet_start = cube_fs;
    p.facet_vertices = cube_fv;
    p.nfacets = 6;
    p.planes = NULL;
    assert_result(fsp_clip_build(&out, &p, NULL, small, sizeof small, &d), FSP_E_BUFFER, &d);
    assert_null(out);
    assert_int_equal((int)fsp_clip_workspace_size(-1, 6, 24), 0);
    assert_int_equal((int)fsp_clip_workspace_size(8, FSP_CLIP_MAX_FACETS + 1, 24), 0);
    p.nfacets = 3;
    assert_result(fsp_clip_build(&out, &p, NULL, small, sizeof small, &d), FSP_E_NOT_CLOSED, &d);
    p.nfacets = 6;
    p.nvertices = FSP_CLIP_MAX_VERTICES + 1; /* refused before the arrays are read */
    assert_result(fsp_clip_build(&out, &p, NULL, small, sizeof small, &d), FSP_E_TOO_LARGE, &d);
    assert_null(out);
}

static void method_names_are_the_csv_names(void **state)
{
    (void)state;
    assert_string_equal(fsp_clip_method_name(FSP_CLIP_CYRUS_BECK_SCALAR), "cyrus_beck_scalar");
    assert_string_equal(fsp_clip_method_name(FSP_CLIP_CYRUS_BECK_SIMD), "cyrus_beck_simd");
    assert_string_equal(fsp_clip_method_name(FSP_CLIP_DUAL_PLANE), "dual_plane");
    assert_string_equal(fsp_clip_method_name(FSP_CLIP_DUAL_PLANE_CUT), "dual_plane_cut");
    assert_string_equal(fsp_clip_method_name(FSP_CLIP_WALK), "walk");
    assert_null(fsp_clip_method_name(FSP_CLIP_METHOD_COUNT));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(cube_answers_are_the_hand_computed_ones),
        cmocka_unit_test(tetrahedron_answers_are_the_hand_computed_ones),
        cmocka_unit_test(dodecahedron_from_qhull_has_twelve_pentagons),
        cmocka_unit_test(methods_agree_with_the_oracle_on_the_cube),
        cmocka_unit_test(methods_agree_with_the_oracle_on_every_family),
        cmocka_unit_test(methods_agree_with_the_oracle_on_flat_and_long_hulls),
        cmocka_unit_test(simd_treats_signed_zero_parallel_planes_like_the_oracle),
        PER_PATH(simd_agrees_with_the_oracle_on_every_path_and_block_size),
        PER_PATH(batch_agrees_with_the_oracle_on_every_path_and_group),
        cmocka_unit_test(avx2_batch_gives_the_one_line_answers_bit_for_bit),
        PER_PATH(batch_lane_the_group_cannot_certify_goes_alone_to_the_one_line_method),
        PER_PATH(batch_culls_only_what_misses_the_bounding_sphere),
        { "batch_cull_follows_its_rule_and_keeps_its_rounding_slack_avx2",
          batch_cull_follows_its_rule_and_keeps_its_rounding_slack, NULL, NULL, (void *)&path_avx2 },
        { "batch_cull_follows_its_rule_and_keeps_its_rounding_slack_avx512",
          batch_cull_follows_its_rule_and_keeps_its_rounding_slack, NULL, NULL, (void *)&path_avx512 },
        cmocka_unit_test(walk_batch_ahead_agrees_with_the_oracle),
        cmocka_unit_test(methods_agree_with_the_oracle_where_the_box_centre_is_outside),
        cmocka_unit_test(methods_agree_with_the_oracle_on_coplanar_neighbours),
        cmocka_unit_test(methods_agree_with_the_oracle_when_vertices_lie_off_the_planes),
        cmocka_unit_test(simd_path_is_the_widest_the_cpu_has_up_to_the_request),
        cmocka_unit_test(qhull_merged_coplanar_facets_clip_like_the_cube),
        cmocka_unit_test(open_polyhedron_is_not_closed),
        cmocka_unit_test(dented_cube_is_not_convex),
        cmocka_unit_test(inward_planes_are_an_orientation_error),
        cmocka_unit_test(bad_data_gives_its_code),
        cmocka_unit_test(method_names_are_the_csv_names),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
