/* tests/test_fit_eyes.c — `fit`'s eye trims from the detected lids (tools/fit_eyes.c) on a
 * mask whose surface is known: the lid points are put on it at chosen (u, w), so the
 * trim's points, the opening and every guard have values worked out by hand. */
#include <math.h>
#include <string.h>

#include "testutil.h"
#include "fit_eyes.h"

/* A lid hexagon round (u, w) = (uc, wc): corners half a `width` (along w) either side,
 * the lids `gap` apart (along u), in iBUG order (corner at small w, the upper lid from
 * small w to large, the other corner, the lower lid back). */
static void hexagon(double uw[6][2], double uc, double wc, double width, double gap)
{
    const double du[6] = { 0, -0.5, -0.5, 0, 0.5, 0.5 }, dw[6] = { -0.5, -1.0 / 6, 1.0 / 6, 0.5, 1.0 / 6, -1.0 / 6 };
    int k;
    for (k = 0; k < 6; k++) {
        uw[k][0] = uc + du[k] * gap;
        uw[k][1] = wc + dw[k] * width;
    }
}

/* A dlib detection whose lid points (36-47) lie on the mask's surface at `right` and
 * `left` (the eye centres' mean of them), seen along z. */
static void detection_on(tool_detection *d, const fsp_mask *m, double right[6][2], double left[6][2])
{
    int e, k;
    memset(d, 0, sizeof *d);
    d->used = TOOL_DETECTOR_DLIB;
    d->has68 = 1;
    d->view_dir[2] = 1;
    for (e = 0; e < 2; e++)
        for (k = 0; k < 6; k++) {
            fsp_real p[FSP_MASK_DIM];
            double(*uw)[2] = e ? left : right;
            fsp_mask_eval(m, uw[k][0], uw[k][1], p, NULL, NULL);
            d->p68[36 + 6 * e + k][2] = p[0];
            d->p68[36 + 6 * e + k][3] = p[1];
            d->p68[36 + 6 * e + k][4] = p[2];
        }
}

/* The opening fit_eyes.h defines, of six points' x and y (the view along z). */
static double ear(const tool_detection *d, int first)
{
    const double(*p)[5] = (const double(*)[5])d->p68[first];
    double w = hypot(p[0][2] - p[3][2], p[0][3] - p[3][3]);
    return (hypot(p[1][2] - p[5][2], p[1][3] - p[5][3]) + hypot(p[2][2] - p[4][2], p[2][3] - p[4][3])) / (2 * w);
}

static fsp_mask g_mask, g_before;
static tool_detection g_d;
static fit_eye_report g_rep;

static void setup_mask(void)
{
    test_plane_mask(&g_mask, 1); /* a bumpy sheet: the closest point takes Newton's steps */
    fsp_mask_default_trims(&g_mask);
    g_before = g_mask;
    test_poison(&g_rep, sizeof g_rep);
}

/* The canonical mask and two open eyes, 1.2 wide and their lids 0.4 apart, round the
 * eye-centre control points (4, 5) and (4, 8). */
static void two_open_eyes(double r[6][2], double l[6][2])
{
    setup_mask();
    hexagon(r, 4.0, 5.0, 1.2, 0.4);
    hexagon(l, 4.0, 8.0, 1.2, 0.4);
}

static void fit_eyes_open_lids_become_trims_through_the_lid_points(void **state)
{
    double r[6][2], l[6][2];
    int e, k;
    (void)state;
    setup_mask();
    hexagon(r, 4.0, 5.0, 1.2, 0.4);
    hexagon(l, 4.1, 8.0, 1.1, 0.45);
    detection_on(&g_d, &g_mask, r, l);
    assert_true(ear(&g_d, 36) > 0.25 && ear(&g_d, 42) > 0.25);
    fit_eye_trims(&g_mask, &g_d, &g_rep);
    assert_int_equal(g_rep.detected, 1);
    assert_int_equal(g_mask.ntrims, 3);
    for (e = 0; e < 2; e++) {
        double(*uw)[2] = e ? l : r;
        const fsp_trim *t = &g_mask.trims[e];
        assert_int_equal(g_rep.kind[e], FIT_EYE_LIDS);
        assert_string_equal(g_rep.note[e], "");
        assert_string_equal(t->name, e ? "left_eye" : "right_eye");
        assert_int_equal(t->n, 6 * FIT_EYE_STEPS);
        assert_near(g_rep.opening[e], ear(&g_d, 36 + 6 * e), 1e-12);
        for (k = 0; k < 6; k++) { /* the lid points are the outline's vertices 0, 16, ... */
            assert_near(t->uw[FIT_EYE_STEPS * k][0], uw[k][0], 1e-6);
            assert_near(t->uw[FIT_EYE_STEPS * k][1], uw[k][1], 1e-6);
            assert_near(g_rep.distance[e][k], 0, 1e-6);
        }
    }
    /* the hole is the lids' opening: its middle inside, the canonical ellipse's reach
     * beyond the corners (w 4.38) and the lids (u 3.68) skin */
    assert_int_equal(fsp_mask_trim_at(&g_mask, 4.0, 5.0), 0);
    assert_int_equal(fsp_mask_trim_at(&g_mask, 4.1, 8.0), 1);
    assert_int_equal(fsp_mask_trim_at(&g_mask, 4.0, 4.3), -1);
    assert_int_equal(fsp_mask_trim_at(&g_mask, 3.7, 5.0), -1);
    assert_memory_equal(&g_mask.trims[2], &g_before.trims[2], sizeof g_mask.trims[2]);
}

static void fit_eyes_closed_eye_has_no_hole_and_the_open_one_keeps_its_lids(void **state)
{
    double r[6][2], l[6][2];
    (void)state;
    setup_mask();
    /* the right eye's lids 0.05 of its width apart (closed), the left's at the bound's
     * other side */
    hexagon(r, 4.0, 5.0, 1.2, 0.06);
    hexagon(l, 4.0, 8.0, 1.2, 0.30);
    detection_on(&g_d, &g_mask, r, l);
    assert_true(ear(&g_d, 36) < 0.1 && ear(&g_d, 42) > FIT_EYE_CLOSED);
    fit_eye_trims(&g_mask, &g_d, &g_rep);
    assert_int_equal(g_rep.kind[0], FIT_EYE_CLOSED_NONE);
    assert_int_equal(g_rep.kind[1], FIT_EYE_LIDS);
    assert_int_equal(g_mask.ntrims, 2);
    assert_string_equal(g_mask.trims[0].name, "left_eye");
    assert_memory_equal(&g_mask.trims[1], &g_before.trims[2], sizeof g_mask.trims[1]);
    assert_int_equal(fsp_mask_trim_at(&g_mask, 4.0, 5.0), -1);
    assert_int_equal(fsp_mask_trim_at(&g_mask, 4.0, 8.0), 0);
}

static void fit_eyes_opening_just_under_the_bound_is_closed_and_just_over_open(void **state)
{
    /* the same eye with its gap 0.9 and 1.1 times what gives FIT_EYE_CLOSED */
    double r[6][2], l[6][2];
    int k;
    (void)state;
    for (k = 0; k < 2; k++) {
        double g, f = k ? 1.1 : 0.9;
        setup_mask();
        hexagon(r, 4.0, 5.0, 1.2, 0.2);
        hexagon(l, 4.0, 8.0, 1.2, 0.4);
        detection_on(&g_d, &g_mask, r, l);
        g = 0.2 * FIT_EYE_CLOSED / ear(&g_d, 36) * f; /* the opening is about linear in the gap */
        hexagon(r, 4.0, 5.0, 1.2, g);
        detection_on(&g_d, &g_mask, r, l);
        assert_true(k ? ear(&g_d, 36) > FIT_EYE_CLOSED : ear(&g_d, 36) < FIT_EYE_CLOSED);
        fit_eye_trims(&g_mask, &g_d, &g_rep);
        assert_int_equal(g_rep.kind[0], k ? FIT_EYE_LIDS : FIT_EYE_CLOSED_NONE);
        assert_int_equal(g_mask.ntrims, k ? 3 : 2);
    }
}

/* The guards: each leaves that eye's canonical trim as it was and says why. */
static void expect_canonical(int e, const char *note)
{
    int i;
    assert_int_equal(g_rep.kind[e], FIT_EYE_CANONICAL);
    assert_string_equal(g_rep.note[e], note);
    for (i = 0; i < g_mask.ntrims; i++)
        if (!strcmp(g_mask.trims[i].name, e ? "left_eye" : "right_eye"))
            break;
    assert_true(i < g_mask.ntrims);
    assert_memory_equal(&g_mask.trims[i], &g_before.trims[e], sizeof g_mask.trims[i]);
}

static void fit_eyes_without_the_68_points_keeps_the_canonical_trims(void **state)
{
    double r[6][2], l[6][2];
    (void)state;
    two_open_eyes(r, l);
    detection_on(&g_d, &g_mask, r, l);
    g_d.has68 = 0;
    fit_eye_trims(&g_mask, &g_d, &g_rep);
    assert_int_equal(g_rep.detected, 0);
    assert_memory_equal(&g_mask, &g_before, sizeof g_mask);
    g_d.has68 = 1;
    g_d.used = TOOL_DETECTOR_GEOMETRIC;
    fit_eye_trims(&g_mask, &g_d, &g_rep);
    assert_memory_equal(&g_mask, &g_before, sizeof g_mask);
    fit_eye_trims(&g_mask, NULL, &g_rep);
    assert_memory_equal(&g_mask, &g_before, sizeof g_mask);
    assert_int_equal(g_rep.kind[0], FIT_EYE_CANONICAL);
    assert_int_equal(g_rep.kind[1], FIT_EYE_CANONICAL);
}

static void fit_eyes_lid_point_off_the_surface_keeps_that_eye_canonical(void **state)
{
    double r[6][2], l[6][2], eye;
    int k;
    (void)state;
    for (k = 0; k < 2; k++) {
        two_open_eyes(r, l);
        detection_on(&g_d, &g_mask, r, l);
        eye = 0;
        { /* the eye distance: the lid hexagons' centres (their means) apart */
            double a[3] = { 0, 0, 0 };
            int i, q;
            for (i = 0; i < 6; i++)
                for (q = 0; q < 3; q++)
                    a[q] += (g_d.p68[42 + i][2 + q] - g_d.p68[36 + i][2 + q]) / 6;
            eye = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
        }
        /* lid point 44 lifted along z (the sheet's normal there is near z) by 1.1 and
         * 0.9 times the bound: off, and on */
        g_d.p68[44][4] += (k ? 0.9 : 1.1) * FIT_EYE_FAR * eye;
        fit_eye_trims(&g_mask, &g_d, &g_rep);
        assert_int_equal(g_rep.kind[0], FIT_EYE_LIDS);
        if (k) {
            assert_int_equal(g_rep.kind[1], FIT_EYE_LIDS);
        } else {
            assert_true(g_rep.distance[1][2] > FIT_EYE_FAR);
            expect_canonical(1, "a lid point lies off the surface");
        }
    }
}

static void fit_eyes_lids_out_of_order_keep_the_canonical_trim(void **state)
{
    double r[6][2], l[6][2], t[2];
    (void)state;
    /* the upper lid below the lower one (37 <-> 41, 38 <-> 40) */
    two_open_eyes(r, l);
    memcpy(t, r[1], sizeof t), memcpy(r[1], r[5], sizeof t), memcpy(r[5], t, sizeof t);
    memcpy(t, r[2], sizeof t), memcpy(r[2], r[4], sizeof t), memcpy(r[4], t, sizeof t);
    detection_on(&g_d, &g_mask, r, l);
    fit_eye_trims(&g_mask, &g_d, &g_rep);
    expect_canonical(0, "the lid points are out of order");
    assert_int_equal(g_rep.kind[1], FIT_EYE_LIDS);
    /* a corner (45) inside the lids' span along w */
    two_open_eyes(r, l);
    l[3][1] = 8.1;
    detection_on(&g_d, &g_mask, r, l);
    fit_eye_trims(&g_mask, &g_d, &g_rep);
    assert_int_equal(g_rep.kind[0], FIT_EYE_LIDS);
    expect_canonical(1, "the lid points are out of order");
}

static void fit_eyes_crossing_outline_keeps_the_canonical_trim(void **state)
{
    /* upper lid points in order along u but swapped along w: 36-37 and 38-39 cross at
     * w 5.0 (both at u 3.867), though the corners lie beyond and the upper lid above */
    double r[6][2], l[6][2];
    (void)state;
    two_open_eyes(r, l);
    r[1][0] = r[2][0] = 3.8;
    r[1][1] = 5.3;
    r[2][1] = 4.7;
    detection_on(&g_d, &g_mask, r, l);
    fit_eye_trims(&g_mask, &g_d, &g_rep);
    expect_canonical(0, "the lids' outline crosses itself");
    assert_int_equal(g_rep.kind[1], FIT_EYE_LIDS);
}

static void fit_eyes_overlapping_eyes_keep_both_canonical_trims(void **state)
{
    /* the left eye's inner corner (42) right of the right eye's inner corner (39) */
    double r[6][2], l[6][2];
    (void)state;
    setup_mask();
    hexagon(r, 4.0, 5.0, 1.2, 0.4);
    hexagon(l, 4.0, 6.4, 1.8, 0.4);
    assert_true(l[0][1] < r[3][1]);
    detection_on(&g_d, &g_mask, r, l);
    fit_eye_trims(&g_mask, &g_d, &g_rep);
    expect_canonical(0, "the eyes' outlines overlap");
    expect_canonical(1, "the eyes' outlines overlap");
    assert_memory_equal(&g_mask, &g_before, sizeof g_mask);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(fit_eyes_open_lids_become_trims_through_the_lid_points),
        cmocka_unit_test(fit_eyes_closed_eye_has_no_hole_and_the_open_one_keeps_its_lids),
        cmocka_unit_test(fit_eyes_opening_just_under_the_bound_is_closed_and_just_over_open),
        cmocka_unit_test(fit_eyes_without_the_68_points_keeps_the_canonical_trims),
        cmocka_unit_test(fit_eyes_lid_point_off_the_surface_keeps_that_eye_canonical),
        cmocka_unit_test(fit_eyes_lids_out_of_order_keep_the_canonical_trim),
        cmocka_unit_test(fit_eyes_crossing_outline_keeps_the_canonical_trim),
        cmocka_unit_test(fit_eyes_overlapping_eyes_keep_both_canonical_trims),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
