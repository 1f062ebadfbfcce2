/* tests/test_bspline.c — knots, basis, derivatives, curve and surface evaluation. */
#include <math.h>
#include <string.h>

#include "testutil.h"

static void knots_clamped_match_the_canonical_vectors(void **state)
{
    /* DESIGN.md: across 0 0 0 0 1 .. 12 13 13 13 13, down 0 0 0 0 1 .. 9 10 10 10 10. */
    static const fsp_real want_w[20] = { 0, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 13, 13, 13 };
    static const fsp_real want_u[17] = { 0, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 10, 10, 10 };
    fsp_real k[32];
    int i;
    (void)state;
    test_poison_reals(k, 32);
    assert_int_equal(fsp_knots_clamped(k, 16, 4), 20);
    for (i = 0; i < 20; i++)
        assert_near(k[i], want_w[i], 0);
    assert_near(k[20], TEST_POISON, 0);
    assert_int_equal(fsp_knots_clamped(k, 13, 4), 17);
    for (i = 0; i < 17; i++)
        assert_near(k[i], want_u[i], 0);
}

static void knots_check_rejects_decreasing_and_overfull_knots(void **state)
{
    fsp_real k[8] = { 0, 0, 0, 1, 0.5, 2, 2, 2 };
    fsp_real k2[8] = { 0, 0, 0, 0, 1, 1, 1, 1 };
    fsp_diag d;
    (void)state;
    assert_result(fsp_knots_check(k, 5, 3, &d), FSP_E_RANGE, &d);
    assert_int_equal(d.index, 4); /* 0.5 after 1 */
    assert_ok(fsp_knots_check(k2, 4, 4, &d), &d);
    k2[3] = 0.0;
    k2[4] = 0.0; /* five equal knots at order 4 */
    assert_result(fsp_knots_check(k2, 4, 4, &d), FSP_E_RANGE, &d);
    assert_int_equal(d.index, 4); /* the fifth zero */
}

static void span_finds_the_interval_and_closes_the_right_end(void **state)
{
    fsp_real k[20];
    (void)state;
    fsp_knots_clamped(k, 16, 4);
    assert_int_equal(fsp_bspline_span(k, 16, 4, 0.0), 3);
    assert_int_equal(fsp_bspline_span(k, 16, 4, 0.5), 3);
    assert_int_equal(fsp_bspline_span(k, 16, 4, 1.0), 4);
    assert_int_equal(fsp_bspline_span(k, 16, 4, 12.999), 15);
    assert_int_equal(fsp_bspline_span(k, 16, 4, 13.0), 15);
    assert_int_equal(fsp_bspline_span(k, 16, 4, 99.0), 15);
    assert_int_equal(fsp_bspline_span(k, 16, 4, -3.0), 3);
}

/* Partition of unity, for every order and many t, including non-uniform knots. */
static void basis_sums_to_one_for_every_order(void **state)
{
    test_rng rng = { 1 };
    int order;
    (void)state;
    for (order = 2; order <= FSP_ORDER_MAX; order++) {
        fsp_real k[32], b[FSP_ORDER_MAX * FSP_ORDER_MAX];
        int n = 9, i, trial;
        fsp_knots_clamped(k, n, order);
        for (i = order; i < n; i++) /* perturb interior knots, keeping them increasing */
            k[i] += test_rng_uniform(&rng, -0.3, 0.3);
        for (trial = 0; trial < 200; trial++) {
            fsp_real t = test_rng_uniform(&rng, k[order - 1], k[n]), sum = 0;
            int span = fsp_bspline_span(k, n, order, t), j;
            fsp_bspline_basis(k, order, span, t, 0, b);
            for (j = 0; j < order; j++) {
                assert_true(b[j] >= -1e-15);
                sum += b[j];
            }
            assert_near(sum, 1.0, 1e-14);
        }
    }
}

/* The value of N_{i,k}(t) by the recursive Cox–de Boor definition: an independent
 * second method for the triangular scheme. */
static fsp_real cox_de_boor(const fsp_real *k, int i, int order, fsp_real t)
{
    fsp_real a = 0, b = 0;
    if (order == 1)
        return k[i] <= t && t < k[i + 1] ? 1.0 : 0.0;
    if (k[i + order - 1] > k[i])
        a = (t - k[i]) / (k[i + order - 1] - k[i]) * cox_de_boor(k, i, order - 1, t);
    if (k[i + order] > k[i + 1])
        b = (k[i + order] - t) / (k[i + order] - k[i + 1]) * cox_de_boor(k, i + 1, order - 1, t);
    return a + b;
}

static void basis_matches_the_recursive_definition_and_finite_differences(void **state)
{
    test_rng rng = { 2 };
    int order;
    (void)state;
    for (order = 2; order <= FSP_ORDER_MAX; order++) {
        fsp_real k[32], b[FSP_ORDER_MAX * FSP_ORDER_MAX], bp[FSP_ORDER_MAX * FSP_ORDER_MAX],
            bm[FSP_ORDER_MAX * FSP_ORDER_MAX];
        int n = 10, trial, nd = order - 1 < 2 ? order - 1 : 2;
        fsp_knots_clamped(k, n, order);
        for (trial = 0; trial < 100; trial++) {
            fsp_real t = test_rng_uniform(&rng, 0.01, (fsp_real)(n - order + 1) - 0.01);
            fsp_real h = 1e-6;
            int span = fsp_bspline_span(k, n, order, t), j;
            /* keep t +- h inside one span so the derivative is smooth there */
            if (t - h < k[span] || t + h > k[span + 1])
                continue;
            fsp_bspline_basis(k, order, span, t, nd, b);
            fsp_bspline_basis(k, order, span, t + h, nd, bp);
            fsp_bspline_basis(k, order, span, t - h, nd, bm);
            for (j = 0; j < order; j++) {
                assert_near(b[j], cox_de_boor(k, span - order + 1 + j, order, t), 1e-13);
                if (nd >= 1)
                    assert_near(b[order + j], (bp[j] - bm[j]) / (2 * h), 1e-6);
                if (nd >= 2)
                    assert_near(b[2 * order + j], (bp[order + j] - bm[order + j]) / (2 * h), 1e-5);
            }
        }
    }
}

static void curve_reproduces_a_straight_line_from_greville_points(void **state)
{
    /* A spline whose control points are (greville_i, 2 greville_i + 1) is that line. */
    fsp_real k[32], cp[2 * 12], out[4];
    int i, n = 12, order = 4;
    (void)state;
    fsp_knots_clamped(k, n, order);
    for (i = 0; i < n; i++) {
        fsp_real g = fsp_bspline_greville(k, order, i);
        cp[2 * i] = g;
        cp[2 * i + 1] = 2 * g + 1;
    }
    for (i = 0; i <= 90; i++) {
        fsp_real t = 9.0 * i / 90.0;
        fsp_bspline_curve_eval(cp, n, 2, k, order, t, 1, out);
        assert_near(out[0], t, 1e-13);
        assert_near(out[1], 2 * t + 1, 1e-13);
        assert_near(out[2], 1.0, 1e-12);
        assert_near(out[3], 2.0, 1e-12);
    }
}

static void greville_of_interior_mask_points_is_index_minus_one(void **state)
{
    fsp_real k[20];
    int c;
    (void)state;
    fsp_knots_clamped(k, 16, 4);
    for (c = 2; c <= 13; c++)
        assert_near(fsp_bspline_greville(k, 4, c), c - 1, 1e-15);
}

static void surface_partials_and_normal_match_finite_differences(void **state)
{
    test_rng rng = { 3 };
    fsp_real ku[17], kw[20], cp[13 * 16 * 3];
    fsp_surface s;
    int i, trial;
    (void)state;
    fsp_knots_clamped(ku, 13, 4);
    fsp_knots_clamped(kw, 16, 4);
    for (i = 0; i < 13 * 16 * 3; i++)
        cp[i] = test_rng_uniform(&rng, -1, 1);
    s.cp = cp;
    s.rows = 13;
    s.cols = 16;
    s.dim = 3;
    s.knots_u = ku;
    s.knots_w = kw;
    s.order_u = s.order_w = 4;
    for (trial = 0; trial < 200; trial++) {
        fsp_real u = test_rng_uniform(&rng, 0.1, 9.9), w = test_rng_uniform(&rng, 0.1, 12.9);
        fsp_real p[3], du[3], dw[3], duu[3], duw[3], dww[3], a[3], b[3], c[3], d[3], n[3];
        fsp_real h = 1e-6, cr[3], len;
        int j;
        fsp_surface_eval2(&s, u, w, p, du, dw, duu, duw, dww);
        fsp_surface_eval(&s, u + h, w, a, NULL, NULL);
        fsp_surface_eval(&s, u - h, w, b, NULL, NULL);
        fsp_surface_eval(&s, u, w + h, c, NULL, NULL);
        fsp_surface_eval(&s, u, w - h, d, NULL, NULL);
        for (j = 0; j < 3; j++) {
            assert_near(du[j], (a[j] - b[j]) / (2 * h), 1e-6);
            assert_near(dw[j], (c[j] - d[j]) / (2 * h), 1e-6);
        }
        fsp_surface_eval(&s, u + h, w, NULL, a, c);
        fsp_surface_eval(&s, u - h, w, NULL, b, d);
        for (j = 0; j < 3; j++) {
            assert_near(duu[j], (a[j] - b[j]) / (2 * h), 1e-5);
            assert_near(duw[j], (c[j] - d[j]) / (2 * h), 1e-5);
        }
        fsp_surface_eval(&s, u, w + h, NULL, NULL, a);
        fsp_surface_eval(&s, u, w - h, NULL, NULL, b);
        for (j = 0; j < 3; j++)
            assert_near(dww[j], (a[j] - b[j]) / (2 * h), 1e-5);
        assert_true(fsp_surface_normal(&s, u, w, n));
        cr[0] = du[1] * dw[2] - du[2] * dw[1];
        cr[1] = du[2] * dw[0] - du[0] * dw[2];
        cr[2] = du[0] * dw[1] - du[1] * dw[0];
        len = sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]);
        for (j = 0; j < 3; j++)
            assert_near(n[j], cr[j] / len, 1e-12);
    }
}

static void surface_normal_of_a_collapsed_net_is_zero(void **state)
{
    fsp_real ku[8], kw[8], cp[4 * 4 * 3] = { 0 };
    fsp_real n[3] = { 9, 9, 9 };
    fsp_surface s;
    (void)state;
    fsp_knots_clamped(ku, 4, 4);
    fsp_knots_clamped(kw, 4, 4);
    s.cp = cp;
    s.rows = s.cols = 4;
    s.dim = 3;
    s.knots_u = ku;
    s.knots_w = kw;
    s.order_u = s.order_w = 4;
    assert_int_equal(fsp_surface_normal(&s, 0.5, 0.5, n), 0);
    assert_near(n[0], 0, 0);
    assert_near(n[1], 0, 0);
    assert_near(n[2], 0, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(knots_clamped_match_the_canonical_vectors),
        cmocka_unit_test(knots_check_rejects_decreasing_and_overfull_knots),
        cmocka_unit_test(span_finds_the_interval_and_closes_the_right_end),
        cmocka_unit_test(basis_sums_to_one_for_every_order),
        cmocka_unit_test(basis_matches_the_recursive_definition_and_finite_differences),
        cmocka_unit_test(curve_reproduces_a_straight_line_from_greville_points),
        cmocka_unit_test(greville_of_interior_mask_points_is_index_minus_one),
        cmocka_unit_test(surface_partials_and_normal_match_finite_differences),
        cmocka_unit_test(surface_normal_of_a_collapsed_net_is_zero),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
