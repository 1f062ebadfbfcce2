/* tests/test_refine.c — refinement overlays (src/refine.c): layout, frames, evaluation
 * against a direct tensor-product sum, C2 continuity across the border, riding along with
 * the base, and the least-squares fit of the overlays. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

static fsp_mask base, refined;

/* A smooth, curved base net (never degenerate): x across, y down, z a dome with noise. */
static void curved_base(fsp_mask *m, test_rng *rng)
{
    const fsp_real *ku = fsp_mask_knots_u(), *kw = fsp_mask_knots_w();
    int r, c;
    fsp_mask_init(m);
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++) {
            fsp_real u = fsp_bspline_greville(ku, 4, r), w = fsp_bspline_greville(kw, 4, c);
            m->cp[r][c][0] = w - 6.5 + test_rng_uniform(rng, -0.1, 0.1);
            m->cp[r][c][1] = 5.0 - u + test_rng_uniform(rng, -0.1, 0.1);
            m->cp[r][c][2] = 3.0 - 0.05 * ((u - 5) * (u - 5) + (w - 6.5) * (w - 6.5)) +
                             test_rng_uniform(rng, -0.2, 0.2);
            m->cp[r][c][3] = w / FSP_MASK_WMAX;
            m->cp[r][c][4] = u / FSP_MASK_UMAX;
        }
}

static void add_regions(fsp_mask *m, int levels)
{
    static const char *const names[2] = { "mouth", "eyes" };
    int level, k, rect[4];
    fsp_diag d;
    for (level = 1; level <= levels; level++)
        for (k = 0; k < 2; k++) {
            assert_true(fsp_refine_region_rect(names[k], level, rect));
            assert_ok(fsp_refine_add(m, names[k], level, rect, &d), &d);
        }
}

static void random_offsets(fsp_mask *m, test_rng *rng, double size)
{
    int i, k, n = fsp_refine_cp_count(m);
    for (i = 0; i < n; i++)
        for (k = 0; k < 3; k++)
            m->ocp[i][k] = test_rng_uniform(rng, -size, size);
}

static void refine_add_lays_out_the_shipped_regions(void **state)
{
    static const int want[4] = { 55, 55, 85, 125 };
    int k;
    (void)state;
    fsp_mask_init(&refined);
    add_regions(&refined, 2);
    assert_int_equal(refined.noverlays, 4);
    for (k = 0; k < 4; k++) {
        const fsp_overlay *o = &refined.overlays[k];
        /* (spans * 2^level - 3) free control points each way */
        assert_int_equal(o->rows, ((o->u1 - o->u0) << o->level) - 3);
        assert_int_equal(o->cols, ((o->w1 - o->w0) << o->level) - 3);
        assert_int_equal(o->rows * o->cols, want[k]);
        assert_int_equal(o->first, k == 0 ? 0 : refined.overlays[k - 1].first + want[k - 1]);
    }
    assert_int_equal(fsp_refine_cp_count(&refined), 320);
}

#define ACCEPT_ONE_ROW FSP_RESULT_COUNT /* not a result: the case that must succeed */

static void refine_add_rejects_bad_overlays_and_leaves_the_mask(void **state)
{
    static const struct {
        const char *name;
        int level, rect[4];
        int want;
    } cases[] = {
        { "x", 0, { 5, 9, 3, 10 }, FSP_E_RANGE },
        { "x", 3, { 5, 9, 3, 10 }, FSP_E_RANGE },
        { "x", 1, { -1, 9, 3, 10 }, FSP_E_RANGE },
        { "x", 1, { 5, 11, 3, 10 }, FSP_E_RANGE },
        { "x", 1, { 5, 9, 3, 14 }, FSP_E_RANGE },
        { "x", 1, { 5, 5, 3, 10 }, FSP_E_RANGE },
        { "x", 1, { 5, 6, 3, 10 }, FSP_E_RANGE },  /* 2 - 3 free rows */
        { "x", 1, { 5, 7, 3, 10 }, ACCEPT_ONE_ROW }, /* 1 free row: fine */
        { "mouth", 1, { 5, 9, 3, 10 }, FSP_E_DUPLICATE },
        { "mouth", 2, { 5, 9, 3, 10 }, FSP_OK },
        { "", 1, { 5, 9, 3, 10 }, FSP_E_SYNTAX },
        { "a b", 1, { 5, 9, 3, 10 }, FSP_E_SYNTAX },
        { "y", 2, { 0, 10, 0, 13 }, FSP_E_TOO_LARGE }, /* 37 x 49 control points */
    };
    size_t k;
    fsp_diag d;
    (void)state;
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        fsp_mask before;
        int rect[4];
        fsp_mask_init(&refined);
        assert_true(fsp_refine_region_rect("mouth", 1, rect));
        assert_ok(fsp_refine_add(&refined, "mouth", 1, rect, &d), &d);
        before = refined;
        if (cases[k].want == ACCEPT_ONE_ROW) {
            assert_ok(fsp_refine_add(&refined, cases[k].name, cases[k].level, cases[k].rect, &d), &d);
            assert_int_equal(refined.overlays[1].rows, 1);
            continue;
        }
        assert_result(fsp_refine_add(&refined, cases[k].name, cases[k].level, cases[k].rect, &d),
                      (fsp_result)cases[k].want, &d);
        if (cases[k].want != FSP_OK)
            assert_memory_equal(&refined, &before, sizeof before);
    }
    /* More than FSP_REFINE_MAX overlays. */
    fsp_mask_init(&refined);
    for (k = 0; k < FSP_REFINE_MAX; k++) {
        char name[8];
        const int rect[4] = { 0, 2, 0, 2 };
        snprintf(name, sizeof name, "o%d", (int)k);
        assert_ok(fsp_refine_add(&refined, name, 1, rect, &d), &d);
    }
    {
        const int rect[4] = { 0, 2, 0, 2 };
        assert_result(fsp_refine_add(&refined, "one_more", 1, rect, &d), FSP_E_TOO_LARGE, &d);
    }
}

static void frame_is_orthonormal_along_the_surface(void **state)
{
    test_rng rng = { 7 };
    fsp_surface s;
    int k, a, b;
    (void)state;
    curved_base(&base, &rng);
    fsp_mask_surface(&base, &s);
    for (k = 0; k < 50; k++) {
        fsp_real u = test_rng_uniform(&rng, 0.5, 9.5), w = test_rng_uniform(&rng, 0.5, 12.5);
        fsp_real f[3][3], du[5], dw[5], lu = 0, c = 0, det;
        fsp_refine_frame(&base, u, w, f);
        fsp_surface_eval(&s, u, w, NULL, du, dw);
        for (a = 0; a < 3; a++)
            for (b = 0; b < 3; b++)
                assert_near(f[a][0] * f[b][0] + f[a][1] * f[b][1] + f[a][2] * f[b][2], a == b, 1e-12);
        for (a = 0; a < 3; a++)
            lu += du[a] * du[a];
        lu = sqrt(lu);
        for (a = 0; a < 3; a++) {
            assert_near(f[0][a], du[a] / lu, 1e-12);         /* e1 along S_u */
            c += f[2][a] * dw[a];
        }
        assert_near(c, 0.0, 1e-12);                           /* n normal to S_w too */
        det = f[0][0] * (f[1][1] * f[2][2] - f[1][2] * f[2][1]) -
              f[0][1] * (f[1][0] * f[2][2] - f[1][2] * f[2][0]) +
              f[0][2] * (f[1][0] * f[2][1] - f[1][1] * f[2][0]);
        assert_near(det, 1.0, 1e-12);                         /* right-handed */
        assert_true(f[2][0] * (du[1] * dw[2] - du[2] * dw[1]) + f[2][1] * (du[2] * dw[0] - du[0] * dw[2]) +
                        f[2][2] * (du[0] * dw[1] - du[1] * dw[0]) > 0);
    }
}

/* The reference: each overlay as a plain tensor-product B-spline over its full net (the
 * three zero rings included) on the extended uniform knots, evaluated by Cox–de Boor
 * (fsp_surface_eval2), its control points D = frame at the Greville point times offset. */
static fsp_real full_net[40 * 52 * 3];

static void direct_sum(const fsp_mask *m, fsp_real u, fsp_real w, fsp_real out[6][3])
{
    int k, i, j, c, e;
    memset(out, 0, sizeof(fsp_real) * 18);
    for (k = 0; k < m->noverlays; k++) {
        const fsp_overlay *o = &m->overlays[k];
        fsp_real h = 1.0 / (1 << o->level), ku[64], kw[64], v[6][3];
        int nr = o->rows + 6, nc = o->cols + 6;
        fsp_surface s;
        if (u < o->u0 || u > o->u1 || w < o->w0 || w > o->w1)
            continue;  /* outside its domain the overlay is zero (tested separately) */
        /* full control point m = free i + 3 has support [ku[m], ku[m + 4]] */
        for (i = 0; i < nr + 4; i++)
            ku[i] = o->u0 + (i - 3) * h;
        for (j = 0; j < nc + 4; j++)
            kw[j] = o->w0 + (j - 3) * h;
        memset(full_net, 0, sizeof full_net);
        for (i = 0; i < o->rows; i++)
            for (j = 0; j < o->cols; j++) {
                fsp_real f[3][3], gu = o->u0 + (i + 2) * h, gw = o->w0 + (j + 2) * h;
                fsp_refine_frame(m, gu, gw, f);
                for (c = 0; c < 3; c++) {
                    fsp_real dsum = 0;
                    for (e = 0; e < 3; e++)
                        dsum += m->ocp[o->first + i * o->cols + j][e] * f[e][c];
                    full_net[((i + 3) * nc + (j + 3)) * 3 + c] = dsum;
                }
            }
        /* The full net has rows + 6 control points on rows + 10 knots; its domain
         * [ku[3], ku[nr]] is the overlay's rectangle. */
        s.cp = full_net;
        s.rows = nr;
        s.cols = nc;
        s.dim = 3;
        s.knots_u = ku;
        s.knots_w = kw;
        s.order_u = s.order_w = 4;
        fsp_surface_eval2(&s, u, w, v[0], v[1], v[2], v[3], v[4], v[5]);
        for (i = 0; i < 6; i++)
            for (c = 0; c < 3; c++)
                out[i][c] += v[i][c];
    }
}

static void overlays_equal_a_direct_sum_of_tensor_product_bsplines(void **state)
{
    test_rng rng = { 11 };
    fsp_real world[FSP_REFINE_MAX_CPS * 3];
    int k, d, c;
    (void)state;
    curved_base(&base, &rng);
    refined = base;
    add_regions(&refined, 2);
    random_offsets(&refined, &rng, 0.3);
    fsp_refine_resolve(&refined, world);
    for (k = 0; k < 400; k++) {
        fsp_real u = k < 4 ? (k & 1 ? 5.0 : 9.0) : test_rng_uniform(&rng, 0, 10);
        fsp_real w = k < 4 ? (k & 2 ? 3.0 : 10.0) : test_rng_uniform(&rng, 0, 13);
        fsp_real want[6][3], got[6][3], fast[6][3], p[6][5], b[6][5];
        fsp_surface s;
        direct_sum(&refined, u, w, want);
        fsp_refine_offset(&refined, NULL, u, w, got);
        fsp_refine_offset(&refined, world, u, w, fast);
        /* and through the one evaluation everything uses */
        fsp_mask_eval2(&refined, u, w, p[0], p[1], p[2], p[3], p[4], p[5]);
        fsp_mask_surface(&base, &s);
        fsp_surface_eval2(&s, u, w, b[0], b[1], b[2], b[3], b[4], b[5]);
        for (d = 0; d < 6; d++)
            for (c = 0; c < 3; c++) {
                double tol = 1e-11 * (d == 0 ? 1 : d < 3 ? 10 : 100);
                assert_near(got[d][c], want[d][c], tol);
                assert_near(fast[d][c], want[d][c], tol);
                assert_near(p[d][c] - b[d][c], want[d][c], tol);
            }
        assert_near(p[0][3], b[0][3], 0); /* texture coordinates are the base's */
        assert_near(p[0][4], b[0][4], 0);
    }
}

/* The other overlays' sum (all but overlay k) at (u, w): component c of derivative d. */
static fsp_real offs_other(const fsp_mask *m, int k, fsp_real u, fsp_real w, int d, int c)
{
    static fsp_mask rest;
    fsp_real off[6][3];
    int j, n = 0;
    rest = *m;
    for (j = 0; j < m->noverlays; j++)
        if (j != k)
            rest.overlays[n++] = m->overlays[j];
    rest.noverlays = n;
    fsp_refine_offset(&rest, NULL, u, w, off);
    return off[d][c];
}

static void refined_surface_is_c2_across_each_overlay_border(void **state)
{
    test_rng rng = { 13 };
    int k, side, t, d, c;
    const double eps = 1e-6;
    fsp_surface s;
    (void)state;
    curved_base(&base, &rng);
    fsp_mask_surface(&base, &s);
    refined = base;
    add_regions(&refined, 2);
    random_offsets(&refined, &rng, 0.3);
    for (k = 0; k < refined.noverlays; k++) {
        const fsp_overlay *o = &refined.overlays[k];
        for (side = 0; side < 4; side++)
            for (t = 1; t < 10; t++) {
                /* a point on the border, then one just outside and one just inside */
                fsp_real a = t / 10.0, u, w, du = 0, dw = 0, in[6][5], out[6][5], off[6][3];
                fsp_real bi[6][5], bo[6][5];
                switch (side) {
                case 0: u = o->u0; w = o->w0 + a * (o->w1 - o->w0); du = eps; break;
                case 1: u = o->u1; w = o->w0 + a * (o->w1 - o->w0); du = -eps; break;
                case 2: w = o->w0; u = o->u0 + a * (o->u1 - o->u0); dw = eps; break;
                default: w = o->w1; u = o->u0 + a * (o->u1 - o->u0); dw = -eps; break;
                }
                /* the refined surface minus the base (a polynomial, C2 everywhere) on
                 * either side of the border: zero outside, and inside it and its first two
                 * derivatives go to zero as eps^3, eps^2, eps (a jump of any of them would
                 * show as a value of order |D| / h^d) */
                fsp_mask_eval2(&refined, u + du, w + dw, in[0], in[1], in[2], in[3], in[4], in[5]);
                fsp_mask_eval2(&refined, u - du, w - dw, out[0], out[1], out[2], out[3], out[4], out[5]);
                fsp_surface_eval2(&s, u + du, w + dw, bi[0], bi[1], bi[2], bi[3], bi[4], bi[5]);
                fsp_surface_eval2(&s, u - du, w - dw, bo[0], bo[1], bo[2], bo[3], bo[4], bo[5]);
                for (d = 0; d < 6; d++)
                    for (c = 0; c < 3; c++) {
                        double tol = d == 0 ? 1e-12 : d < 3 ? 1e-9 : 1e-3;
                        assert_near(in[d][c] - bi[d][c], offs_other(&refined, k, u + du, w + dw, d, c), tol);
                        assert_near(out[d][c] - bo[d][c], offs_other(&refined, k, u - du, w - dw, d, c), tol);
                    }
                /* this overlay alone: it and its two derivatives vanish on the border */
                {
                    fsp_mask one = refined;
                    one.noverlays = 1;
                    one.overlays[0] = *o;
                    fsp_refine_offset(&one, NULL, u, w, off);
                    for (d = 0; d < 6; d++)
                        for (c = 0; c < 3; c++)
                            assert_near(off[d][c], 0.0, 1e-12);
                    /* and a little way inside it is not zero: the test above can fail */
                    fsp_refine_offset(&one, NULL, u + 2e5 * du, w + 2e5 * dw, off);
                    assert_true(fabs(off[0][0]) + fabs(off[0][1]) + fabs(off[0][2]) > 1e-6);
                }
            }
    }
}

/* The offset of a single non-zero overlay control point at its own Greville point is
 * N_i M_j D_ij; seen in the frame there it is N_i M_j o_ij however the base moves. */
static void single_offset_in_local_frame(const fsp_mask *m, int k, int i, int j, fsp_real got[3])
{
    const fsp_overlay *o = &m->overlays[k];
    fsp_real gu, gw, f[3][3], p[5], b[5];
    fsp_surface s;
    int e;
    fsp_refine_greville(o, i, j, &gu, &gw);
    fsp_refine_frame(m, gu, gw, f);
    fsp_mask_eval(m, gu, gw, p, NULL, NULL);
    fsp_mask_surface(m, &s);
    fsp_surface_eval(&s, gu, gw, b, NULL, NULL);
    for (e = 0; e < 3; e++)
        got[e] = f[e][0] * (p[0] - b[0]) + f[e][1] * (p[1] - b[1]) + f[e][2] * (p[2] - b[2]);
}

static void overlays_ride_along_with_action_units(void **state)
{
    static fsp_au_table table;
    static fsp_mask posed_base, posed;
    fsp_au_weights wts;
    test_rng rng = { 17 };
    fsp_diag d;
    fsp_real before[3], after[3], moved = 0;
    int k, r, c, e;
    (void)state;
    curved_base(&base, &rng);
    fsp_mask_default_trims(&base);
    assert_ok(fsp_au_table_default(&table), NULL);
    fsp_au_weights_clear(&wts);
    assert_ok(fsp_au_weights_add_expr(&wts, &table, "friendly", 1.0), NULL);
    for (k = 0; k < 2; k++) {
        const int cpi[2][2] = { { 2, 5 }, { 1, 4 } }; /* mouth: near (6.5, 6); eyes: (3, 6.5) */
        int rect[4];
        fsp_mask_init(&refined);
        refined = base;
        assert_true(fsp_refine_region_rect(k == 0 ? "mouth" : "eyes", 1, rect));
        assert_ok(fsp_refine_add(&refined, k == 0 ? "mouth" : "eyes", 1, rect, &d), &d);
        refined.ocp[cpi[k][0] * refined.overlays[0].cols + cpi[k][1]][0] = 0.05;
        refined.ocp[cpi[k][0] * refined.overlays[0].cols + cpi[k][1]][1] = -0.03;
        refined.ocp[cpi[k][0] * refined.overlays[0].cols + cpi[k][1]][2] = 0.2;
        assert_ok(fsp_facs_pose(&posed, &refined, &table, &wts), NULL);
        assert_ok(fsp_facs_pose(&posed_base, &base, &table, &wts), NULL);
        /* the posed refined mask has the posed base's control points and the same offsets */
        assert_memory_equal(posed.cp, posed_base.cp, sizeof posed.cp);
        assert_memory_equal(posed.ocp, refined.ocp, sizeof posed.ocp);
        for (r = 0; r < FSP_MASK_ROWS; r++)
            for (c = 0; c < FSP_MASK_COLS; c++)
                for (e = 0; e < 3; e++)
                    moved += fabs(posed.cp[r][c][e] - base.cp[r][c][e]);
        single_offset_in_local_frame(&refined, 0, cpi[k][0], cpi[k][1], before);
        single_offset_in_local_frame(&posed, 0, cpi[k][0], cpi[k][1], after);
        /* N_i M_j at the Greville point of a uniform cubic B-spline: (2/3)^2 */
        assert_near(before[0], 0.05 * 4.0 / 9.0, 1e-12);
        assert_near(before[2], 0.2 * 4.0 / 9.0, 1e-12);
        for (e = 0; e < 3; e++)
            assert_near(after[e], before[e], 1e-12);
    }
    assert_true(moved > 1e-3); /* the expression did move the base */
}

static void a_rigid_motion_of_the_base_moves_the_refined_surface_rigidly(void **state)
{
    test_rng rng = { 19 };
    const double ca = cos(0.7), sa = sin(0.7), t[3] = { 0.3, -2.0, 5.0 };
    static fsp_mask moved;
    int r, c, k;
    (void)state;
    curved_base(&base, &rng);
    refined = base;
    add_regions(&refined, 2);
    random_offsets(&refined, &rng, 0.2);
    moved = refined;
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++) {
            fsp_real *p = moved.cp[r][c], x = p[0], z = p[2];
            p[0] = ca * x + sa * z + t[0];
            p[1] += t[1];
            p[2] = -sa * x + ca * z + t[2];
        }
    for (k = 0; k < 200; k++) {
        fsp_real u = test_rng_uniform(&rng, 0, 10), w = test_rng_uniform(&rng, 0, 13), a[5], b[5];
        fsp_mask_eval(&refined, u, w, a, NULL, NULL);
        fsp_mask_eval(&moved, u, w, b, NULL, NULL);
        assert_near(b[0], ca * a[0] + sa * a[2] + t[0], 1e-12);
        assert_near(b[1], a[1] + t[1], 1e-12);
        assert_near(b[2], -sa * a[0] + ca * a[2] + t[2], 1e-12);
    }
}

/* ---- the fit ---- */

static fsp_scan scan;
static fsp_params params;

/* Samples of `m`'s refined surface at a regular grid of parameters (kept in params). */
static void sample_surface(const fsp_mask *m, int rows, int cols)
{
    int g, h;
    assert_ok(fsp_scan_reset(&scan, rows, cols), NULL);
    params.rows = rows;
    params.cols = cols;
    params.separable = 0;
    for (g = 0; g < rows; g++)
        for (h = 0; h < cols; h++) {
            int s = g * cols + h;
            fsp_real p[5], u = 10.0 * g / (rows - 1), w = 13.0 * h / (cols - 1);
            fsp_mask_eval(m, u, w, p, NULL, NULL);
            memcpy(scan.xyz[s], p, sizeof scan.xyz[s]);
            scan.valid[s] = 1;
            params.uw[s][0] = u;
            params.uw[s][1] = w;
        }
}

static void *refine_work(const fsp_refine_desc *desc, size_t *size)
{
    *size = fsp_refine_workspace_size(&scan, desc);
    return malloc(*size);
}

/* m refined by fsp_refine_fit on the shared scan and parameters, which must succeed. */
static void refit(fsp_mask *m, const fsp_refine_desc *desc, fsp_refine_report *rep)
{
    size_t wsize;
    void *work = refine_work(desc, &wsize);
    fsp_diag d;
    assert_ok(fsp_refine_fit(m, &scan, &params, desc, work, wsize, rep, &d), &d);
    free(work);
}

static void fit_recovers_a_bump_the_overlay_space_holds(void **state)
{
    test_rng rng = { 23 };
    static fsp_mask truth, fitted;
    fsp_refine_desc desc = { FSP_REFINE_MOUTH | FSP_REFINE_EYES, 2, -1.0, 1, 0, 0, 0, 0 };
    fsp_refine_report rep;
    int k, i, j;
    (void)state;
    curved_base(&base, &rng);
    /* The truth: a bump in the level-1 mouth space (control points of rows 2..4, support
     * u in [6, 9], clear of the band u in [5, 6] the eyes' overlay shares) and one in the
     * level-1 eye space (rows 0..1, u in [2, 4.5]), both over columns 4..6 (w in [5, 8]),
     * so they vanish at the features' Greville values (the fit holds those); every other
     * offset zero. */
    truth = base;
    add_regions(&truth, 1);
    for (i = 2; i < 5; i++)
        for (j = 4; j < 7; j++)
            for (k = 0; k < 3; k++)
                truth.ocp[truth.overlays[0].first + i * 11 + j][k] = test_rng_uniform(&rng, -0.2, 0.2);
    for (i = 0; i < 2; i++)
        for (j = 4; j < 7; j++)
            for (k = 0; k < 3; k++)
                truth.ocp[truth.overlays[1].first + i * 11 + j][k] = test_rng_uniform(&rng, -0.2, 0.2);
    sample_surface(&truth, 121, 157);
    fitted = base;
    refit(&fitted, &desc, &rep);
    assert_int_equal(rep.noverlays, 4);
    assert_int_equal(fitted.noverlays, 4);
    assert_memory_equal(fitted.cp, base.cp, sizeof base.cp); /* the base is not touched */
    for (k = 0; k < 4; k++) {
        assert_int_equal(rep.overlay[k].cps, fitted.overlays[k].rows * fitted.overlays[k].cols);
        assert_true(rep.overlay[k].samples > 0);
        assert_true(rep.overlay[k].rms_after < 1e-8);
    }
    assert_true(rep.overlay[0].rms_before > 1e-2);
    /* the level-1 offsets are the truth's, the level-2 ones zero */
    for (i = 0; i < 110; i++)
        for (k = 0; k < 3; k++)
            assert_near(fitted.ocp[i][k], truth.ocp[i][k], 1e-8);
    for (i = 110; i < fsp_refine_cp_count(&fitted); i++)
        for (k = 0; k < 3; k++)
            assert_near(fitted.ocp[i][k], 0.0, 1e-8);
    for (k = 0; k < 500; k++) {
        fsp_real u = test_rng_uniform(&rng, 0, 10), w = test_rng_uniform(&rng, 0, 13), a[5], b[5];
        fsp_mask_eval(&truth, u, w, a, NULL, NULL);
        fsp_mask_eval(&fitted, u, w, b, NULL, NULL);
        for (i = 0; i < 3; i++)
            assert_near(b[i], a[i], 1e-8);
    }
}

static void fit_leaves_out_the_samples_inside_the_trims(void **state)
{
    test_rng rng = { 29 };
    static fsp_mask truth, a, b;
    fsp_refine_desc desc = { FSP_REFINE_MOUTH | FSP_REFINE_EYES, 1, 0.0, 1, 0, 0, 0, 0 };
    fsp_refine_report ra, rb;
    size_t wsize;
    void *work;
    int s, hits = 0;
    (void)state;
    curved_base(&base, &rng);
    fsp_mask_default_trims(&base);
    truth = base;
    add_regions(&truth, 1);
    random_offsets(&truth, &rng, 0.1);
    sample_surface(&truth, 101, 131);
    a = b = base;
    work = refine_work(&desc, &wsize);
    assert_ok(fsp_refine_fit(&a, &scan, &params, &desc, work, wsize, &ra, NULL), NULL);
    /* samples inside a hole moved far away change nothing */
    for (s = 0; s < scan.rows * scan.cols; s++)
        if (fsp_mask_trim_at(&base, params.uw[s][0], params.uw[s][1]) >= 0) {
            scan.xyz[s][2] += 100.0;
            hits++;
        }
    assert_true(hits > 50);
    assert_ok(fsp_refine_fit(&b, &scan, &params, &desc, work, wsize, &rb, NULL), NULL);
    free(work);
    assert_memory_equal(a.ocp, b.ocp, sizeof a.ocp);
    assert_int_equal(ra.overlay[0].samples, rb.overlay[0].samples);
}

static void fit_lowers_the_region_error_on_the_synthetic_face(void **state)
{
    static fsp_mask mask, before;
    fsp_synth_desc sd;
    fsp_refine_desc desc = { FSP_REFINE_MOUTH | FSP_REFINE_EYES, 2, 0.0, 0, 0, 0, 0, 0 };
    fsp_refine_report rep;
    fsp_diag d;
    size_t wsize;
    void *work;
    int k;
    (void)state;
    memset(&sd, 0, sizeof sd);
    sd.rows = sd.cols = 120;
    assert_ok(fsp_synth_face(&scan, NULL, &sd), NULL);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    fsp_mask_init(&mask);
    fsp_mask_default_trims(&mask);
    wsize = fsp_fit_workspace_size(&scan);
    work = malloc(wsize);
    assert_ok(fsp_fit_grid(&mask, &scan, &params, NULL, work, wsize, NULL, &d), &d);
    free(work);
    before = mask;
    refit(&mask, &desc, &rep);
    for (k = 0; k < rep.noverlays; k++) {
        print_message("%s %d: rms %g -> %g (closest %g -> %g, worse %d)\n", rep.overlay[k].name,
                      rep.overlay[k].level, rep.overlay[k].rms_before, rep.overlay[k].rms_after,
                      rep.overlay[k].closest_without, rep.overlay[k].closest_with, rep.overlay[k].worse);
        assert_true(rep.overlay[k].rms_after < rep.overlay[k].rms_before);
    }
    /* the mouth's level-1 overlay takes a good part of the error (measured: 0.80x) */
    assert_true(rep.overlay[0].rms_after < 0.85 * rep.overlay[0].rms_before);
    assert_memory_equal(mask.cp, before.cp, sizeof mask.cp);
    /* the features stay where the base put them: the holds (without them the offsets
     * there, inside the holes, are the data's extrapolation) */
    for (k = 0; k < FSP_FEATURE_COUNT; k++) {
        int r, c, e;
        fsp_real a[5], b[5], dd = 0, size = 0;
        fsp_feature_cp((fsp_feature)k, &r, &c);
        fsp_mask_eval(&before, r - 1, c - 1, a, NULL, NULL);
        fsp_mask_eval(&mask, r - 1, c - 1, b, NULL, NULL);
        for (e = 0; e < 3; e++) {
            dd += (a[e] - b[e]) * (a[e] - b[e]);
            size += (before.cp[5][6][e] - before.cp[5][9][e]) * (before.cp[5][6][e] - before.cp[5][9][e]);
        }
        print_message("feature %d moved %g of the eye distance\n", k, sqrt(dd / size));
        assert_true(sqrt(dd / size) < 2e-3);
    }
}

/* The largest angle (radians) between the unit normals of points `step` apart in u or w
 * over the rectangle rect, outside the trims: a smooth surface turns little between
 * neighbours; a fold, where it doubles back, close to pi. */
static double max_normal_turn(const fsp_mask *m, const int rect[4], double step)
{
    int nu = (int)((rect[1] - rect[0]) / step + 0.5), nw = (int)((rect[3] - rect[2]) / step + 0.5);
    int i, j, k;
    double worst = 0;
    for (i = 0; i <= nu; i++)
        for (j = 0; j <= nw; j++) {
            double u = rect[0] + i * step, w = rect[2] + j * step, n[3][3];
            const double at[3][2] = { { u, w }, { u + step, w }, { u, w + step } };
            if (fsp_mask_trim_at(m, u, w) >= 0)
                continue;
            for (k = 0; k < 3; k++) {
                fsp_real p[5], du[5], dw[5], l;
                fsp_mask_eval(m, at[k][0], at[k][1], p, du, dw);
                n[k][0] = du[1] * dw[2] - du[2] * dw[1];
                n[k][1] = du[2] * dw[0] - du[0] * dw[2];
                n[k][2] = du[0] * dw[1] - du[1] * dw[0];
                l = sqrt(n[k][0] * n[k][0] + n[k][1] * n[k][1] + n[k][2] * n[k][2]);
                assert_true(l > 0);
                n[k][0] /= l;
                n[k][1] /= l;
                n[k][2] /= l;
            }
            for (k = 1; k < 3; k++) {
                double c = n[0][0] * n[k][0] + n[0][1] * n[k][1] + n[0][2] * n[k][2];
                if ((k == 1 && i == nu) || (k == 2 && j == nw) ||
                    fsp_mask_trim_at(m, at[k][0], at[k][1]) >= 0)
                    continue;
                worst = fmax(worst, acos(fmax(-1.0, fmin(1.0, c))));
            }
        }
    return worst;
}

/* The plane z = 3 with x = w - 6.5 and y = 5 - u at the Greville values (control points
 * on the plane, so the surface is the plane itself), the default trims, sampled on a
 * 121 x 157 grid at its own parameters (the scan and params of this file). */
static void flat_sheet(fsp_mask *flat)
{
    int r, c;
    fsp_mask_init(flat);
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++) {
            flat->cp[r][c][0] = fsp_bspline_greville(fsp_mask_knots_w(), 4, c) - 6.5;
            flat->cp[r][c][1] = 5.0 - fsp_bspline_greville(fsp_mask_knots_u(), 4, r);
            flat->cp[r][c][2] = 3.0;
        }
    fsp_mask_default_trims(flat);
    sample_surface(flat, 121, 157);
}

static void fit_does_not_fold_where_the_base_lies_beyond_its_curvature_radius(void **state)
{
    /* The nasion of a fitted head in miniature: the skin is a flat sheet, the base dips
     * behind it in a pit between the eye holes (control points (5, 7) and (5, 8), u = 4,
     * w = 6 and 7, pushed back by D), whose radius of curvature along u at the bottom,
     * 1 / (2 D (N(1/2) + N(1/2))) = 0.43, is less than its depth below the skin,
     * D (2/3) (23/24) = 0.77: beyond the pit's centre of curvature each skin sample's
     * closest point on the base is on one wall or the other, so neighbours land on
     * opposite walls, in reverse order. Overlays fitted at such parameters fold. The
     * skin's parameters are given (the sheet's own, as a pinned fit's are), and a fit
     * that follows the skin turns less than the base does: the bound is the base's own
     * largest turn over the same points. */
    static fsp_mask flat;
    const fsp_real D = 1.2;
    fsp_refine_desc desc = { FSP_REFINE_EYES, 2, 0.0, 0, 0, 0, 0, 0 };
    fsp_refine_report rep;
    int rect[4];
    double turn_base, turn;
    (void)state;
    flat_sheet(&flat);
    base = flat;
    base.cp[5][7][2] -= D;
    base.cp[5][8][2] -= D;
    assert_true(fsp_refine_region_rect("eyes", 1, rect));
    turn_base = max_normal_turn(&base, rect, 1.0 / 32);
    refined = base;
    refit(&refined, &desc, &rep);
    turn = max_normal_turn(&refined, rect, 1.0 / 32);
    print_message("largest normal turn 1/32 apart: base %.4f, refined %.4f rad\n", turn_base, turn);
    assert_true(turn_base > 0.05 && turn_base < 0.5); /* the pit is smooth, and there */
    assert_true(turn < turn_base);
    /* and the fit reaches the skin: the pit, 0.77 deep, is taken out */
    assert_true(rep.overlay[1].rms_after < 0.1 * rep.overlay[0].rms_before);
}

/* The smallest cosine between the refined surface's unit normal and the base's over rect
 * (points `step` apart, outside the trims): 1 where the refined surface lies in the base's
 * plane facing the same way; -1 where it has doubled back. */
static double min_normal_agreement(const fsp_mask *r, const fsp_mask *b, const int rect[4], double step)
{
    int nu = (int)((rect[1] - rect[0]) / step + 0.5), nw = (int)((rect[3] - rect[2]) / step + 0.5);
    int i, j, k;
    double worst = 1.0;
    for (i = 0; i <= nu; i++)
        for (j = 0; j <= nw; j++) {
            double u = rect[0] + i * step, w = rect[2] + j * step, n[2][3], l[2];
            const fsp_mask *m[2] = { r, b };
            if (fsp_mask_trim_at(b, u, w) >= 0)
                continue;
            for (k = 0; k < 2; k++) {
                fsp_real p[5], du[5], dw[5];
                fsp_mask_eval(m[k], u, w, p, du, dw);
                n[k][0] = du[1] * dw[2] - du[2] * dw[1];
                n[k][1] = du[2] * dw[0] - du[0] * dw[2];
                n[k][2] = du[0] * dw[1] - du[1] * dw[0];
                l[k] = sqrt(n[k][0] * n[k][0] + n[k][1] * n[k][1] + n[k][2] * n[k][2]);
            }
            if (!(l[0] > 0))
                return -1.0; /* a cusp: the surface has no tangent plane */
            worst = fmin(worst, (n[0][0] * n[1][0] + n[0][1] * n[1][1] + n[0][2] * n[1][2]) / (l[0] * l[1]));
        }
    return worst;
}

static void fit_does_not_fold_where_the_samples_lag_the_base_up_to_the_border(void **state)
{
    /* Below the mouth of a fitted head in miniature: base and skin are the same plane, but
     * every sample's parameters lag its point by half a knot span along u (the skin point
     * at (u, w) is the plane's at (u + 1/2, w)), as a pinned fit's given parameters lag the
     * skin where the base fit's correction moved them. The residuals are then all
     * tangential, and the mouth overlay, which must vanish at its lower border u = 9,
     * can take them out only by compressing the plane faster than it advances: near the
     * border the samples at u in [8.5, 9] ask for points beyond R(9) = S(9), and a
     * least-squares fit doubles back. Every offset lies in the plane, so the refined
     * surface lies in it too and its normal is the base's or the opposite: the test is
     * that it never is the opposite (a fold), and that the overlay still takes most of
     * the lag out. */
    static fsp_mask flat;
    const fsp_real lag = 0.5;
    fsp_refine_desc desc = { FSP_REFINE_MOUTH, 1, 0.0, 0, 0, 0, 0, 0 };
    fsp_refine_report rep;
    fsp_diag d;
    size_t wsize;
    void *work;
    int s, rect[4];
    double agree, agree_off;
    (void)state;
    flat_sheet(&flat);
    for (s = 0; s < scan.rows * scan.cols; s++)
        scan.xyz[s][1] -= lag; /* y = 5 - u: the point half a span further along u */
    assert_true(fsp_refine_region_rect("mouth", 1, rect));
    work = refine_work(&desc, &wsize);
    /* without the guards the fit folds (the mechanism is there; the closest-point guard
     * alone would leave the folded overlay out, farther from the plane than the plane) ... */
    desc.unfold = -1;
    desc.keep_worse = 1;
    refined = flat;
    assert_ok(fsp_refine_fit(&refined, &scan, &params, &desc, work, wsize, &rep, &d), &d);
    agree_off = min_normal_agreement(&refined, &flat, rect, 1.0 / 64);
    /* ... with the fold guard, not */
    desc.unfold = 0;
    desc.keep_worse = 0;
    refined = flat;
    assert_ok(fsp_refine_fit(&refined, &scan, &params, &desc, work, wsize, &rep, &d), &d);
    free(work);
    agree = min_normal_agreement(&refined, &flat, rect, 1.0 / 64);
    print_message("normals' smallest agreement with the base: guard off %.4f, on %.4f; "
                  "rms %.4f -> %.4f (stiffened %d, dropped %d)\n",
                  agree_off, agree, rep.overlay[0].rms_before, rep.overlay[0].rms_after,
                  rep.overlay[0].stiffened, rep.overlay[0].dropped);
    assert_true(agree_off < 0.0);
    assert_true(agree > 0.999); /* in the plane: 1 up to rounding */
    assert_int_equal(rep.overlay[0].dropped, 0);
    assert_true(rep.overlay[0].rms_after < 0.5 * rep.overlay[0].rms_before);
}

/* The rms distance from the valid samples with parameters in rect (the trims' too; with
 * `every` > 0 every every-th of them in grid order) to their closest points on m
 * (fsp_fit_project, fit.c's Newton, from their parameters; the distance at the parameters
 * where that is smaller), as a fit reports rms_closest. */
static double rect_closest_rms(const fsp_mask *m, const int rect[4], int every)
{
    double sse = 0.0;
    int s, n = 0, seen = 0;
    for (s = 0; s < scan.rows * scan.cols; s++) {
        fsp_real u = params.uw[s][0], w = params.uw[s][1], p[5], d, dc;
        if (!scan.valid[s] || u < rect[0] || u > rect[1] || w < rect[2] || w > rect[3] ||
            (every && seen++ % every))
            continue;
        fsp_mask_eval(m, u, w, p, NULL, NULL);
        d = sqrt((p[0] - scan.xyz[s][0]) * (p[0] - scan.xyz[s][0]) +
                 (p[1] - scan.xyz[s][1]) * (p[1] - scan.xyz[s][1]) +
                 (p[2] - scan.xyz[s][2]) * (p[2] - scan.xyz[s][2]));
        dc = fsp_fit_project(m, scan.xyz[s], &u, &w);
        sse += dc < d ? dc * dc : d * d;
        n++;
    }
    return sqrt(sse / n);
}

static void fit_leaves_out_an_overlay_that_pulls_the_surface_off_a_cavity(void **state)
{
    /* An open mouth modelled as a hole, in miniature: the skin is a flat sheet, and
     * through the mouth the grid sees the inside of the head, a cavity far behind the
     * lips. The base reached for it: a pit behind the mouth's trim (control points (8, 7)
     * and (8, 8), at u = 7, w = 6 and 7, pushed back by D), and the cavity's samples,
     * given parameters in a band just below the trim (u in (7.3, 8), as the lower lip's
     * rows of a pinned fit; w in (5, 8)), lie on the pit, 0.4 spans up from their
     * parameters, and those inside the trim on the pit at theirs. The
     * overlay fit lets them go (the robust rounds: they lie D deep from where their
     * parameters put them) and flattens the pit's flanks towards the skin, lifting the
     * pit off the cavity: its samples end farther from the surface than the lips get
     * closer, by more than FSP_REFINE_WORSE times (a deeper pit, D = 4, gives a surface
     * that reaches the cavity again). The figures are fit.c's closest points
     * (rect_closest_rms), not the guard's own. Without the band the overlay stays. */
    static fsp_mask flat, kept, guarded, plain;
    const fsp_real D = 3.0;
    fsp_refine_desc desc = { FSP_REFINE_MOUTH, 1, 0.0, 0, 0, 0, 0, 1 };
    fsp_refine_report rep;
    fsp_diag d;
    size_t wsize;
    void *work;
    int s, k, rect[4], cavity = 0;
    double base_rms, kept_rms;
    test_rng rng = { 37 };
    (void)state;
    flat_sheet(&flat);
    base = flat;
    base.cp[8][7][2] -= D;
    base.cp[8][8][2] -= D;
    assert_true(fsp_refine_region_rect("mouth", 1, rect));
    work = refine_work(&desc, &wsize);
    /* the control: the lips alone, the overlay kept and the same with the guard or not */
    kept = guarded = base;
    assert_ok(fsp_refine_fit(&kept, &scan, &params, &desc, work, wsize, &rep, &d), &d);
    desc.keep_worse = 0;
    assert_ok(fsp_refine_fit(&guarded, &scan, &params, &desc, work, wsize, &rep, &d), &d);
    assert_int_equal(rep.overlay[0].worse, 0);
    assert_memory_equal(guarded.ocp, kept.ocp, sizeof kept.ocp);
    assert_true(rect_closest_rms(&kept, rect, 0) < rect_closest_rms(&base, rect, 0));
    /* the cavity */
    for (s = 0; s < scan.rows * scan.cols; s++) {
        fsp_real u = params.uw[s][0], w = params.uw[s][1], p[5];
        if (u > 7.3 && u < 8.0 && w > 5.0 && w < 8.0) {
            fsp_mask_eval(&base, u - 0.4, w, p, NULL, NULL);
            memcpy(scan.xyz[s], p, sizeof scan.xyz[s]);
            cavity++;
        } else if (fsp_mask_trim_at(&base, u, w) >= 0) {
            fsp_mask_eval(&base, u, w, p, NULL, NULL); /* inside the hole: the pit too */
            memcpy(scan.xyz[s], p, sizeof scan.xyz[s]);
        }
    }
    assert_true(cavity > 100);
    base_rms = rect_closest_rms(&base, rect, 0);
    /* without the guard the overlay leaves the mask worse than its base (the mechanism) */
    desc.keep_worse = 1;
    plain = base;
    assert_ok(fsp_refine_fit(&plain, &scan, &params, &desc, work, wsize, &rep, &d), &d);
    kept_rms = rect_closest_rms(&plain, rect, 0);
    /* with it, the overlay is left out */
    desc.keep_worse = 0;
    guarded = base;
    assert_ok(fsp_refine_fit(&guarded, &scan, &params, &desc, work, wsize, &rep, &d), &d);
    free(work);
    print_message("rms to the closest points over the mouth's samples: base %.5f, overlay kept "
                  "%.5f; guard's figures %.5f -> %.5f, worse %d\n", base_rms, kept_rms,
                  rep.overlay[0].closest_without, rep.overlay[0].closest_with, rep.overlay[0].worse);
    assert_true(kept_rms > FSP_REFINE_WORSE * base_rms);
    assert_int_equal(rep.overlay[0].worse, 1);
    /* the guard's own figures: the same rms over its share of the samples (every
     * FSP_REFINE_GUARD_EVERY-th), its closest points searched from the refinement's last
     * parameters rather than the given ones (a few samples settle elsewhere: 0.2 % here) */
    assert_near(rep.overlay[0].closest_without, rect_closest_rms(&base, rect, FSP_REFINE_GUARD_EVERY),
                1e-2 * base_rms);
    assert_near(rep.overlay[0].closest_with, rect_closest_rms(&plain, rect, FSP_REFINE_GUARD_EVERY),
                1e-2 * kept_rms);
    for (k = 0; k < guarded.overlays[0].rows * guarded.overlays[0].cols; k++)
        for (s = 0; s < 3; s++)
            assert_true(guarded.ocp[k][s] == 0.0);
    for (k = 0; k < 200; k++) {
        fsp_real u = test_rng_uniform(&rng, 0, 10), w = test_rng_uniform(&rng, 0, 13), a[5], b[5];
        fsp_mask_eval(&base, u, w, a, NULL, NULL);
        fsp_mask_eval(&guarded, u, w, b, NULL, NULL);
        for (s = 0; s < 3; s++)
            assert_near(b[s], a[s], 1e-12);
    }
}

static void fit_rejects_bad_descriptors_and_small_work(void **state)
{
    static fsp_mask m;
    fsp_refine_desc desc = { FSP_REFINE_MOUTH, 1, 0.0, 1, 0, 0, 0, 0 };
    char small[64];
    fsp_diag d;
    size_t wsize;
    void *work;
    test_rng rng = { 31 };
    (void)state;
    curved_base(&base, &rng);
    sample_surface(&base, 41, 53);
    m = base;
    assert_result(fsp_refine_fit(&m, &scan, &params, &desc, (void *)((uintptr_t)(small + 8) & ~(uintptr_t)7),
                                 48, NULL, &d),
                  FSP_E_BUFFER, &d);
    desc.levels = 3;
    assert_result(fsp_refine_fit(&m, &scan, &params, &desc, NULL, 0, NULL, &d), FSP_E_RANGE, &d);
    desc.levels = -1;
    assert_result(fsp_refine_fit(&m, &scan, &params, &desc, NULL, 0, NULL, &d), FSP_E_RANGE, &d);
    desc.levels = 1;
    desc.regions = 4;
    assert_result(fsp_refine_fit(&m, &scan, &params, &desc, NULL, 0, NULL, &d), FSP_E_RANGE, &d);
    desc.regions = FSP_REFINE_MOUTH;
    desc.smooth = NAN;
    assert_result(fsp_refine_fit(&m, &scan, &params, &desc, NULL, 0, NULL, &d), FSP_E_NOT_FINITE, &d);
    desc.smooth = 0;
    /* no samples in the rectangle */
    {
        int s;
        for (s = 0; s < scan.rows * scan.cols; s++)
            if (params.uw[s][0] >= 5 && params.uw[s][0] <= 9)
                scan.valid[s] = 0;
    }
    work = refine_work(&desc, &wsize);
    assert_result(fsp_refine_fit(&m, &scan, &params, &desc, work, wsize, NULL, &d),
                  FSP_E_TOO_FEW_POINTS, &d);
    free(work);
    assert_memory_equal(&m, &base, sizeof m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(refine_add_lays_out_the_shipped_regions),
        cmocka_unit_test(refine_add_rejects_bad_overlays_and_leaves_the_mask),
        cmocka_unit_test(frame_is_orthonormal_along_the_surface),
        cmocka_unit_test(overlays_equal_a_direct_sum_of_tensor_product_bsplines),
        cmocka_unit_test(refined_surface_is_c2_across_each_overlay_border),
        cmocka_unit_test(overlays_ride_along_with_action_units),
        cmocka_unit_test(a_rigid_motion_of_the_base_moves_the_refined_surface_rigidly),
        cmocka_unit_test(fit_recovers_a_bump_the_overlay_space_holds),
        cmocka_unit_test(fit_leaves_out_the_samples_inside_the_trims),
        cmocka_unit_test(fit_lowers_the_region_error_on_the_synthetic_face),
        cmocka_unit_test(fit_does_not_fold_where_the_base_lies_beyond_its_curvature_radius),
        cmocka_unit_test(fit_does_not_fold_where_the_samples_lag_the_base_up_to_the_border),
        cmocka_unit_test(fit_leaves_out_an_overlay_that_pulls_the_surface_off_a_cavity),
        cmocka_unit_test(fit_rejects_bad_descriptors_and_small_work),
    };
    /* one grid and its parameters for every test, as large as the largest (121 x 157),
     * reachable until exit as in test_fit */
    test_scan_alloc(&scan, 160, 160);
    test_params_alloc(&params, 160, 160);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
