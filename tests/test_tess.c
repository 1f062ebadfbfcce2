/* tests/test_tess.c — tessellation (src/tess.c): the point-by-point reference against the
 * surface itself, and the per-frame tessellator with its plan against the reference. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

/* ---- the point-by-point reference, fsp_mask_tessellate ---- */

static void tess_counts_are_nu_nw_vertices_and_six_indices_per_cell(void **state)
{
    (void)state;
    assert_int_equal(fsp_tess_vertex_count(0, 0), 61 * 79);
    assert_int_equal(fsp_tess_index_count(0, 0), 6 * 60 * 78);
    assert_int_equal(fsp_tess_vertex_count(2, 2), 4);
    assert_int_equal(fsp_tess_index_count(2, 2), 6);
    assert_int_equal(fsp_tess_vertex_count(5, 0), 5 * 79);
    assert_int_equal(fsp_tess_index_count(0, 3), 6 * 60 * 2);
}

typedef struct tess_bufs {
    float *pos, *nrm, *tex, *par;
    uint32_t *idx;
} tess_bufs;

static fsp_tess tess_alloc(tess_bufs *b, int nu, int nw)
{
    fsp_tess t;
    size_t nv = (size_t)fsp_tess_vertex_count(nu, nw), ni = (size_t)fsp_tess_index_count(nu, nw);
    b->pos = malloc(nv * 3 * sizeof(float));
    b->nrm = malloc(nv * 3 * sizeof(float));
    b->tex = malloc(nv * 2 * sizeof(float));
    b->par = malloc(nv * 2 * sizeof(float));
    b->idx = malloc(ni * sizeof(uint32_t));
    assert_true(b->pos && b->nrm && b->tex && b->par && b->idx);
    memset(b->idx, 0xff, ni * sizeof(uint32_t));
    memset(&t, 0, sizeof t);
    t.nu = nu;
    t.nw = nw;
    t.positions = b->pos;
    t.normals = b->nrm;
    t.texcoords = b->tex;
    t.params = b->par;
    t.indices = b->idx;
    return t;
}

static void tess_free(tess_bufs *b)
{
    free(b->pos);
    free(b->nrm);
    free(b->tex);
    free(b->par);
    free(b->idx);
}

static void tess_vertices_are_the_surface_at_the_grid_parameters(void **state)
{
    static fsp_mask m;
    tess_bufs b;
    const int nu = 6, nw = 8;
    fsp_tess t;
    int i, j, k;
    (void)state;
    test_plane_mask(&m, 1);
    t = tess_alloc(&b, nu, nw);
    assert_int_equal(fsp_mask_tessellate(&m, &t), 2 * (nu - 1) * (nw - 1));
    for (i = 0; i < nu; i++)
        for (j = 0; j < nw; j++) {
            size_t v = (size_t)(i * nw + j);
            fsp_real u = 10.0 * i / (nu - 1), w = 13.0 * j / (nw - 1), p[5], du[5], dw[5], n[3], len;
            fsp_mask_eval(&m, u, w, p, du, dw);
            for (k = 0; k < 3; k++)
                assert_near(b.pos[3 * v + (size_t)k], p[k], 1e-5);
            assert_near(b.tex[2 * v], p[3], 1e-6);
            assert_near(b.tex[2 * v + 1], p[4], 1e-6);
            assert_near(b.par[2 * v], u, 1e-5);
            assert_near(b.par[2 * v + 1], w, 1e-5);
            /* the normal is the unit vector along dS/du x dS/dw */
            n[0] = du[1] * dw[2] - du[2] * dw[1];
            n[1] = du[2] * dw[0] - du[0] * dw[2];
            n[2] = du[0] * dw[1] - du[1] * dw[0];
            len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            assert_true(len > 0);
            for (k = 0; k < 3; k++)
                assert_near(b.nrm[3 * v + (size_t)k], n[k] / len, 1e-5);
            assert_near((double)b.nrm[3 * v] * b.nrm[3 * v] + (double)b.nrm[3 * v + 1] * b.nrm[3 * v + 1] +
                            (double)b.nrm[3 * v + 2] * b.nrm[3 * v + 2],
                        1.0, 1e-6);
        }
    tess_free(&b);
}

static void tess_uses_the_default_61_by_79_grid_and_rejects_bad_sizes(void **state)
{
    static fsp_mask m;
    tess_bufs b;
    fsp_tess t;
    (void)state;
    test_plane_mask(&m, 0);
    t = tess_alloc(&b, 0, 0);
    assert_int_equal(fsp_mask_tessellate(&m, &t), 2 * 60 * 78);
    assert_near(b.par[2 * (61 * 79 - 1)], 10.0, 0);
    assert_near(b.par[2 * (61 * 79 - 1) + 1], 13.0, 0);
    t.nu = 1;
    assert_int_equal(fsp_mask_tessellate(&m, &t), -1);
    t.nu = 1025;
    assert_int_equal(fsp_mask_tessellate(&m, &t), -1);
    t.nu = 4;
    t.nw = -2;
    assert_int_equal(fsp_mask_tessellate(&m, &t), -1);
    tess_free(&b);
    /* normals, texcoords and params may be NULL */
    t = tess_alloc(&b, 3, 3);
    t.normals = NULL;
    t.texcoords = NULL;
    t.params = NULL;
    assert_int_equal(fsp_mask_tessellate(&m, &t), 8);
    tess_free(&b);
}

static void tess_triangles_wind_counter_clockwise_seen_from_plus_z(void **state)
{
    /* The plane z = 0 with x increasing with the column and y decreasing with the row:
     * the front is +z, and every triangle's (p1 - p0) x (p2 - p0) must point that way,
     * as must the vertex normals. */
    static fsp_mask m;
    tess_bufs b;
    const int nu = 7, nw = 9;
    fsp_tess t;
    int tri, ntri, k;
    (void)state;
    test_plane_mask(&m, 0);
    t = tess_alloc(&b, nu, nw);
    ntri = fsp_mask_tessellate(&m, &t);
    assert_int_equal(ntri, 2 * 6 * 8);
    for (tri = 0; tri < ntri; tri++) {
        const float *p0 = b.pos + 3 * b.idx[3 * tri], *p1 = b.pos + 3 * b.idx[3 * tri + 1],
                    *p2 = b.pos + 3 * b.idx[3 * tri + 2];
        double ax = p1[0] - p0[0], ay = p1[1] - p0[1], bx = p2[0] - p0[0], by = p2[1] - p0[1];
        for (k = 0; k < 3; k++)
            assert_true(b.idx[3 * tri + k] < (uint32_t)(nu * nw));
        assert_true(ax * by - ay * bx > 0.0);
    }
    for (k = 0; k < nu * nw; k++) {
        assert_near(b.nrm[3 * k + 0], 0.0, 1e-6);
        assert_near(b.nrm[3 * k + 1], 0.0, 1e-6);
        assert_near(b.nrm[3 * k + 2], 1.0, 1e-6);
    }
    tess_free(&b);
}

static void tess_skip_trimmed_leaves_out_exactly_the_cells_whose_centres_are_trimmed(void **state)
{
    static fsp_mask m;
    tess_bufs b;
    const int nu = 41, nw = 53;
    fsp_tess t;
    int i, j, cells_kept = 0, trimmed = 0, tri = 0, ntri;
    (void)state;
    test_plane_mask(&m, 1);
    fsp_mask_default_trims(&m);
    t = tess_alloc(&b, nu, nw);
    t.skip_trimmed = 1;
    ntri = fsp_mask_tessellate(&m, &t);
    /* Walk the cells in order: each kept cell (i, j) gives two triangles whose first
     * vertex is (i, j) and (i + 1, j). */
    for (i = 0; i + 1 < nu; i++)
        for (j = 0; j + 1 < nw; j++) {
            fsp_real uc = 10.0 * (i + 0.5) / (nu - 1), wc = 13.0 * (j + 0.5) / (nw - 1);
            if (fsp_mask_trim_at(&m, uc, wc) >= 0) {
                trimmed++;
                continue;
            }
            assert_true(tri + 1 < ntri);
            assert_int_equal(b.idx[3 * tri], (uint32_t)(i * nw + j));
            assert_int_equal(b.idx[3 * tri + 3], (uint32_t)((i + 1) * nw + j));
            tri += 2;
            cells_kept++;
        }
    assert_true(trimmed > 0);
    assert_int_equal(ntri, 2 * cells_kept);
    assert_int_equal(ntri, 2 * ((nu - 1) * (nw - 1) - trimmed));
    tess_free(&b);
}

/* ---- the plan ---- */

static void *plan_memory(int nu, int nw, fsp_tess_plan **plan)
{
    size_t size = fsp_tess_plan_size(nu, nw);
    void *mem = malloc(size);
    assert_true(size > 0);
    assert_non_null(mem);
    assert_ok(fsp_tess_plan_init(plan, nu, nw, mem, size), NULL);
    return mem;
}

static void plan_size_is_zero_and_init_a_range_error_outside_2_to_1024(void **state)
{
    static double mem[64];
    fsp_tess_plan *plan = (fsp_tess_plan *)(void *)&mem[1], *keep = plan;
    static const int bad[][2] = { { 1, 5 }, { 5, 1 }, { 1025, 5 }, { 5, 1025 }, { -3, 5 }, { 5, -1 } };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        assert_int_equal(fsp_tess_plan_size(bad[i][0], bad[i][1]), 0);
        assert_int_equal(fsp_tess_plan_init(&plan, bad[i][0], bad[i][1], mem, sizeof mem),
                         FSP_E_RANGE);
        assert_ptr_equal(plan, keep);
    }
    assert_true(fsp_tess_plan_size(2, 2) > 0);
    assert_true(fsp_tess_plan_size(1024, 1024) > fsp_tess_plan_size(1023, 1024));
    assert_int_equal(fsp_tess_plan_size(0, 0), fsp_tess_plan_size(61, 79));
}

static void plan_init_needs_the_whole_size_and_8_byte_alignment(void **state)
{
    size_t size = fsp_tess_plan_size(5, 7);
    double *mem = malloc(size + 16);
    fsp_tess_plan *plan = NULL;
    int nu = -1, nw = -1;
    (void)state;
    assert_non_null(mem);
    assert_int_equal(fsp_tess_plan_init(&plan, 5, 7, mem, size - 1), FSP_E_BUFFER);
    assert_int_equal(fsp_tess_plan_init(&plan, 5, 7, (char *)mem + 4, size), FSP_E_BUFFER);
    assert_int_equal(fsp_tess_plan_init(&plan, 5, 7, NULL, size), FSP_E_BUFFER);
    assert_null(plan);
    assert_ok(fsp_tess_plan_init(&plan, 5, 7, mem, size), NULL);
    assert_ptr_equal(plan, mem);
    fsp_tess_plan_grid(plan, &nu, &nw);
    assert_int_equal(nu, 5);
    assert_int_equal(nw, 7);
    assert_int_equal(fsp_tess_plan_init(&plan, 0, 0, mem, size + 16), FSP_E_BUFFER); /* 61 x 79 */
    free(mem);
}

static void plan_of_zero_sides_is_the_default_61_by_79_grid(void **state)
{
    fsp_tess_plan *plan;
    void *mem = plan_memory(0, 0, &plan);
    int nu, nw;
    (void)state;
    fsp_tess_plan_grid(plan, &nu, &nw);
    assert_int_equal(nu, 61);
    assert_int_equal(nw, 79);
    assert_int_equal(fsp_tess_vertex_count(0, 0), 61 * 79);
    free(mem);
}

/* ---- the per-frame tessellator against the reference ---- */

/* A mask to compare on: the bumpy plane, optionally with randomly displaced control
 * points, and optionally with the first row collapsed to one point (a zero dS/dw along
 * u = 0, where the normal rule for collapsed boundaries applies). */
static void make_test_mask(fsp_mask *m, uint64_t seed, int collapsed)
{
    test_rng rng;
    int r, c, d;
    test_plane_mask(m, 1);
    rng.s = seed;
    if (seed)
        for (r = 0; r < 13; r++)
            for (c = 0; c < 16; c++)
                for (d = 0; d < 3; d++)
                    m->cp[r][c][d] += test_rng_uniform(&rng, -0.3, 0.3);
    if (collapsed)
        for (c = 0; c < 16; c++)
            for (d = 0; d < 3; d++)
                m->cp[0][c][d] = m->cp[0][7][d];
}

/* Normals agree to this (1e-5; a refined mask's steep random offsets, 0.3 on a knot
 * spacing of 1/4, lose about a digit more in float). */
static double normal_tol = 1e-5;

static void compare_with_reference(const fsp_mask *m, int nu, int nw)
{
    fsp_tess_plan *plan;
    void *mem = plan_memory(nu, nw, &plan);
    tess_bufs ref, fast;
    fsp_tess t = tess_alloc(&ref, nu, nw);
    fsp_tess_buffers out;
    int nv = fsp_tess_vertex_count(nu, nw), ni = fsp_tess_index_count(nu, nw), v, k;
    float *inter = malloc((size_t)nv * FSP_TESS_VERTEX_FLOATS * sizeof(float));
    uint32_t *idx = malloc((size_t)ni * sizeof(uint32_t));
    assert_non_null(inter);
    assert_non_null(idx);
    (void)tess_alloc(&fast, nu, nw); /* only its buffers */
    assert_int_equal(fsp_mask_tessellate(m, &t), ni / 3);
    test_poison(fast.pos, (size_t)nv * 3 * sizeof(float));
    test_poison(fast.nrm, (size_t)nv * 3 * sizeof(float));
    test_poison(fast.tex, (size_t)nv * 2 * sizeof(float));
    test_poison(fast.par, (size_t)nv * 2 * sizeof(float));
    test_poison(inter, (size_t)nv * FSP_TESS_VERTEX_FLOATS * sizeof(float));
    out.vertices = inter;
    out.positions = fast.pos;
    out.normals = fast.nrm;
    out.texcoords = fast.tex;
    out.params = fast.par;
    assert_ok(fsp_tess_run(plan, m, &out), NULL);
    for (v = 0; v < nv; v++) {
        const float *o = inter + (size_t)FSP_TESS_VERTEX_FLOATS * (size_t)v;
        for (k = 0; k < 3; k++) {
            assert_near(fast.pos[3 * v + k], ref.pos[3 * v + k], 1e-5);
            assert_near(fast.nrm[3 * v + k], ref.nrm[3 * v + k], normal_tol);
            /* the interleaved buffer holds the very same floats */
            assert_true(o[k] == fast.pos[3 * v + k]);
            assert_true(o[3 + k] == fast.nrm[3 * v + k]);
        }
        for (k = 0; k < 2; k++) {
            assert_near(fast.tex[2 * v + k], ref.tex[2 * v + k], 1e-6);
            assert_true(o[6 + k] == fast.tex[2 * v + k]);
            assert_true(fast.par[2 * v + k] == ref.par[2 * v + k]);
        }
    }
    assert_int_equal(fsp_tess_indices(idx, nu, nw), ni / 3);
    assert_memory_equal(idx, ref.idx, (size_t)ni * sizeof(uint32_t));
    free(idx);
    free(inter);
    tess_free(&ref);
    tess_free(&fast);
    free(mem);
}

static void run_matches_the_reference_on_the_default_grid(void **state)
{
    static fsp_mask m;
    (void)state;
    make_test_mask(&m, 0, 0);
    compare_with_reference(&m, 0, 0);
    make_test_mask(&m, 0x5eed, 0);
    compare_with_reference(&m, 0, 0);
}

static void run_matches_the_reference_on_small_odd_and_large_grids(void **state)
{
    static const int sizes[][2] = { { 2, 2 }, { 2, 9 }, { 17, 33 }, { 200, 3 }, { 1024, 40 } };
    static fsp_mask m;
    size_t i;
    (void)state;
    for (i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
        make_test_mask(&m, 1 + i, 0);
        compare_with_reference(&m, sizes[i][0], sizes[i][1]);
    }
}

/* The mask with overlays: levels 1 and 2 of the shipped regions, or one of them, with
 * random offsets (sizeable next to the plane's spacing of 1). */
static void make_refined_mask(fsp_mask *m, uint64_t seed, int which)
{
    static const char *const names[2] = { "mouth", "eyes" };
    test_rng rng;
    int level, k, i, e, rect[4];
    make_test_mask(m, seed, 0);
    rng.s = seed + 99;
    for (level = 1; level <= 2; level++)
        for (k = 0; k < 2; k++) {
            if ((which == 1 && level != 1) || (which == 2 && (level != 2 || k != 0)))
                continue;
            assert_true(fsp_refine_region_rect(names[k], level, rect));
            assert_ok(fsp_refine_add(m, names[k], level, rect, NULL), NULL);
        }
    for (i = 0; i < fsp_refine_cp_count(m); i++)
        for (e = 0; e < 3; e++)
            m->ocp[i][e] = test_rng_uniform(&rng, -0.3, 0.3);
}

static void run_matches_the_reference_on_refined_masks(void **state)
{
    static const int sizes[][2] = { { 0, 0 }, { 2, 2 }, { 2, 9 }, { 17, 33 }, { 200, 3 }, { 1024, 40 }, { 61, 200 } };
    static fsp_mask m, base;
    size_t i;
    int which;
    (void)state;
    normal_tol = 1e-4;
    for (which = 0; which < 3; which++)
        for (i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
            make_refined_mask(&m, 7 + i, which);
            compare_with_reference(&m, sizes[i][0], sizes[i][1]);
        }
    normal_tol = 1e-5;
    {   /* a non-finite offset is refused before anything is written */
        fsp_tess_plan *plan;
        void *mem = plan_memory(0, 0, &plan);
        float *v = malloc((size_t)fsp_tess_vertex_count(0, 0) * FSP_TESS_VERTEX_FLOATS * sizeof(float));
        fsp_tess_buffers out = { v, NULL, NULL, NULL, NULL };
        size_t bytes = (size_t)fsp_tess_vertex_count(0, 0) * FSP_TESS_VERTEX_FLOATS * sizeof(float);
        unsigned char *before = malloc(bytes);
        assert_non_null(v);
        assert_non_null(before);
        make_refined_mask(&m, 3, 0);
        m.ocp[fsp_refine_cp_count(&m) - 1][1] = NAN;
        test_poison(v, bytes);
        memcpy(before, v, bytes);
        assert_result(fsp_tess_run(plan, &m, &out), FSP_E_NOT_FINITE, NULL);
        assert_memory_equal(v, before, bytes);
        free(before);
        free(v);
        free(mem);
    }
    /* and the overlays do move the surface: the reference is not the base */
    make_refined_mask(&m, 7, 0);
    base = m;
    fsp_refine_clear(&base);
    {
        fsp_real a[5], b[5];
        fsp_mask_eval(&m, 7.0, 6.5, a, NULL, NULL);
        fsp_mask_eval(&base, 7.0, 6.5, b, NULL, NULL);
        assert_true(fabs(a[0] - b[0]) + fabs(a[1] - b[1]) + fabs(a[2] - b[2]) > 1e-2);
    }
}

static void run_matches_the_reference_where_the_base_collapses_under_an_overlay(void **state)
{
    /* Base rows 5..12 collapsed to the origin: below u = 5 the base is one point with
     * dS/du = dS/dw = 0 exactly, so at the Greville points of the mouth's overlays the
     * frame is the identity (refine.h), one float cannot find from the partials: those
     * control points take the double path. Their offsets are then model-space vectors,
     * and the surface there is the overlays alone. Near u = 5 the partials shrink towards
     * zero, where float's frames give way to double's. */
    static fsp_mask m;
    int r, c, d;
    (void)state;
    normal_tol = 1e-4;
    make_refined_mask(&m, 11, 0);
    for (r = 5; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++)
            for (d = 0; d < 3; d++)
                m.cp[r][c][d] = 0.0;
    compare_with_reference(&m, 0, 0);
    compare_with_reference(&m, 17, 33);
    normal_tol = 1e-5;
}

static void run_matches_the_reference_where_a_boundary_row_collapses(void **state)
{
    static fsp_mask m;
    fsp_tess_plan *plan;
    void *mem = plan_memory(9, 11, &plan);
    float nrm[9 * 11 * 3];
    fsp_tess_buffers out;
    int j;
    (void)state;
    make_test_mask(&m, 0, 1);
    compare_with_reference(&m, 9, 11);
    /* Row u = 0 is one point: its normals come from a step inside, not (0, 0, 0). */
    memset(&out, 0, sizeof out);
    out.normals = nrm;
    assert_ok(fsp_tess_run(plan, &m, &out), NULL);
    for (j = 0; j < 11; j++)
        assert_near((double)nrm[3 * j] * nrm[3 * j] + (double)nrm[3 * j + 1] * nrm[3 * j + 1] +
                        (double)nrm[3 * j + 2] * nrm[3 * j + 2],
                    1.0, 1e-5);
    free(mem);
}

static void normals_of_a_tilted_plane_with_a_collapsed_row_are_its_analytic_normal(void **state)
{
    /* Every control point on the plane z = 0.3 x + 0.2 y, x growing with w and y falling
     * with u (the front faces +z, tess.h), and row 0 collapsed to one of its points, which
     * is on the plane too: the surface is that plane, so every normal, the collapsed row's
     * included, is (-0.3, -0.2, 1) / |.| — its direction and its orientation. Both the
     * reference and the per-frame tessellator, plain and with an overlay over the collapsed
     * row (offsets along e1, o = (0.002, 0, 0), a fifth of the net's spacing: the surface
     * slides within the plane, so its normal is the same), and with the whole net moved
     * along the plane by `shift`: at the origin the collapsed row's dS/dw is exactly 0, moved
     * away rounding leaves it about 1e-17 of the coordinates long and its cross product with
     * dS/du a direction of noise, which the collapse rule must not take for a normal. */
    static const double shifts[][2] = { { 0, 0 }, { 2.0, -1.0 }, { -7.5, 30.0 }, { 1e3, 1e3 } };
    static fsp_mask m;
    const fsp_real *ku = fsp_mask_knots_u(), *kw = fsp_mask_knots_w();
    const int nu = 9, nw = 11;
    const double len = sqrt(0.09 + 0.04 + 1), want[3] = { -0.3 / len, -0.2 / len, 1 / len };
    fsp_tess_plan *plan;
    void *mem = plan_memory(nu, nw, &plan);
    tess_bufs ref;
    fsp_tess t = tess_alloc(&ref, nu, nw);
    float nrm[9 * 11 * 3];
    fsp_tess_buffers out;
    int r, c, v, pass, refined, k;
    size_t sh;
    (void)state;
    for (sh = 0; sh < sizeof shifts / sizeof shifts[0]; sh++)
        for (refined = 0; refined < 2; refined++) {
            fsp_mask_init(&m);
            for (r = 0; r < FSP_MASK_ROWS; r++)
                for (c = 0; c < FSP_MASK_COLS; c++) {
                    fsp_real x = r == 0 ? 0 : 0.01 * (fsp_bspline_greville(kw, 4, c) - 6.5);
                    fsp_real y = -0.01 * fsp_bspline_greville(ku, 4, r);
                    x += shifts[sh][0];
                    y += shifts[sh][1];
                    m.cp[r][c][0] = x;
                    m.cp[r][c][1] = y;
                    m.cp[r][c][2] = 0.3 * x + 0.2 * y;
                }
            if (refined) {
                const int rect[4] = { 0, 2, 3, 10 };
                assert_ok(fsp_refine_add(&m, "top", 1, rect, NULL), NULL);
                for (k = 0; k < fsp_refine_cp_count(&m); k++)
                    m.ocp[k][0] = 0.002;
            }
            assert_int_equal(fsp_mask_tessellate(&m, &t), 2 * (nu - 1) * (nw - 1));
            memset(&out, 0, sizeof out);
            out.normals = nrm;
            assert_ok(fsp_tess_run(plan, &m, &out), NULL);
            for (pass = 0; pass < 2; pass++) {
                const float *n = pass == 0 ? ref.nrm : nrm;
                for (v = 0; v < nu * nw; v++) {
                    double dot = n[3 * v] * want[0] + n[3 * v + 1] * want[1] + n[3 * v + 2] * want[2];
                    if (!(dot > 1 - 1e-5))
                        fail_msg("%s, shift (%g, %g)%s: vertex (%d, %d): normal (%g, %g, %g), "
                                 "n . expected = %g",
                                 pass == 0 ? "reference" : "per-frame", shifts[sh][0], shifts[sh][1],
                                 refined ? ", refined" : "", v / nw, v % nw, n[3 * v], n[3 * v + 1],
                                 n[3 * v + 2], dot);
                }
            }
        }
    tess_free(&ref);
    free(mem);
}

static void run_refuses_a_non_finite_control_point_and_writes_nothing(void **state)
{
    static fsp_mask m;
    fsp_tess_plan *plan;
    void *mem = plan_memory(4, 5, &plan);
    float v[4 * 5 * FSP_TESS_VERTEX_FLOATS], keep[4 * 5 * FSP_TESS_VERTEX_FLOATS];
    fsp_tess_buffers out;
    (void)state;
    test_plane_mask(&m, 0);
    m.cp[12][15][4] = NAN;
    test_poison(v, sizeof v);
    memcpy(keep, v, sizeof v);
    memset(&out, 0, sizeof out);
    out.vertices = v;
    assert_result(fsp_tess_run(plan, &m, &out), FSP_E_NOT_FINITE, NULL);
    assert_memory_equal(v, keep, sizeof v);
    m.cp[12][15][4] = 0;
    m.cp[0][0][0] = INFINITY;
    assert_result(fsp_tess_run(plan, &m, &out), FSP_E_NOT_FINITE, NULL);
    assert_memory_equal(v, keep, sizeof v);
    free(mem);
}

static void a_plan_copied_bytewise_tessellates_alike(void **state)
{
    static fsp_mask m;
    fsp_tess_plan *plan, *copy = NULL;
    size_t size = fsp_tess_plan_size(13, 21);
    void *mem = plan_memory(13, 21, &plan), *mem2 = malloc(size);
    float a[13 * 21 * FSP_TESS_VERTEX_FLOATS], b[13 * 21 * FSP_TESS_VERTEX_FLOATS];
    fsp_tess_buffers out;
    (void)state;
    assert_non_null(mem2);
    make_test_mask(&m, 99, 0);
    memcpy(mem2, mem, size);
    memset(mem, 0xa5, size); /* the original is gone */
    copy = mem2;
    memset(&out, 0, sizeof out);
    out.vertices = b;
    assert_ok(fsp_tess_run(copy, &m, &out), NULL);
    assert_ok(fsp_tess_plan_init(&plan, 13, 21, mem, size), NULL);
    out.vertices = a;
    assert_ok(fsp_tess_run(plan, &m, &out), NULL);
    assert_memory_equal(a, b, sizeof a);
    free(mem);
    free(mem2);
}

/* Local support: control point (2, 3) acts on u in [0, 3] and w in [0, 4] only (its knot
 * spans), so moving it leaves every vertex outside that box exactly as it was. */
static void moving_a_control_point_leaves_vertices_outside_its_support_bit_for_bit(void **state)
{
    static fsp_mask m, moved;
    enum { NV = 61 * 79 * FSP_TESS_VERTEX_FLOATS };
    static float a[NV], b[NV];
    fsp_tess_plan *plan;
    void *mem = plan_memory(0, 0, &plan);
    fsp_tess_buffers out;
    int i, j, inside_changed = 0;
    (void)state;
    make_test_mask(&m, 7, 0);
    moved = m;
    moved.cp[2][3][1] += 0.5;
    moved.cp[2][3][3] += 0.25;
    memset(&out, 0, sizeof out);
    out.vertices = a;
    assert_ok(fsp_tess_run(plan, &m, &out), NULL);
    out.vertices = b;
    assert_ok(fsp_tess_run(plan, &moved, &out), NULL);
    for (i = 0; i < 61; i++)
        for (j = 0; j < 79; j++) {
            double u = 10.0 * i / 60, w = 13.0 * j / 78;
            size_t v = (size_t)(i * 79 + j) * FSP_TESS_VERTEX_FLOATS;
            int same = memcmp(a + v, b + v, FSP_TESS_VERTEX_FLOATS * sizeof(float)) == 0;
            if (u > 3.0 + 1e-9 || w > 4.0 + 1e-9)
                assert_true(same);
            else if (u < 3.0 - 1e-9 && w < 4.0 - 1e-9)
                inside_changed += !same;
        }
    assert_true(inside_changed > 100);
    free(mem);
}

static void indices_reject_sizes_outside_2_to_1024(void **state)
{
    uint32_t idx[6];
    (void)state;
    assert_int_equal(fsp_tess_indices(idx, 1, 5), -1);
    assert_int_equal(fsp_tess_indices(idx, 5, 1025), -1);
    assert_int_equal(fsp_tess_indices(idx, 2, 2), 2);
    /* (0, 2, 1) and (2, 3, 1): counter-clockwise with w to the right and u downwards */
    assert_int_equal(idx[0], 0);
    assert_int_equal(idx[1], 2);
    assert_int_equal(idx[2], 1);
    assert_int_equal(idx[3], 2);
    assert_int_equal(idx[4], 3);
    assert_int_equal(idx[5], 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(tess_counts_are_nu_nw_vertices_and_six_indices_per_cell),
        cmocka_unit_test(tess_vertices_are_the_surface_at_the_grid_parameters),
        cmocka_unit_test(tess_uses_the_default_61_by_79_grid_and_rejects_bad_sizes),
        cmocka_unit_test(tess_triangles_wind_counter_clockwise_seen_from_plus_z),
        cmocka_unit_test(tess_skip_trimmed_leaves_out_exactly_the_cells_whose_centres_are_trimmed),
        cmocka_unit_test(plan_size_is_zero_and_init_a_range_error_outside_2_to_1024),
        cmocka_unit_test(plan_init_needs_the_whole_size_and_8_byte_alignment),
        cmocka_unit_test(plan_of_zero_sides_is_the_default_61_by_79_grid),
        cmocka_unit_test(run_matches_the_reference_on_the_default_grid),
        cmocka_unit_test(run_matches_the_reference_on_small_odd_and_large_grids),
        cmocka_unit_test(run_matches_the_reference_on_refined_masks),
        cmocka_unit_test(run_matches_the_reference_where_the_base_collapses_under_an_overlay),
        cmocka_unit_test(run_matches_the_reference_where_a_boundary_row_collapses),
        cmocka_unit_test(normals_of_a_tilted_plane_with_a_collapsed_row_are_its_analytic_normal),
        cmocka_unit_test(run_refuses_a_non_finite_control_point_and_writes_nothing),
        cmocka_unit_test(a_plan_copied_bytewise_tessellates_alike),
        cmocka_unit_test(moving_a_control_point_leaves_vertices_outside_its_support_bit_for_bit),
        cmocka_unit_test(indices_reject_sizes_outside_2_to_1024),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
