/* tests/test_fit_mouth.c — `fit`'s mouth trim on an open mouth (tools/fit_mouth.c, linked
 * from the tool's own object): the trim through the inner lips on a surface whose closest
 * points are known exactly, and each guard that keeps the canonical trim (a closed mouth,
 * no 68 points, no eye distance, an inner lip point off the surface, inner lips out of order
 * or crossing), which a head rarely reaches: a real detection gives lips in order on the
 * skin. tests/cli_open_mouth.sh runs the path on a head. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fit_mouth.h"
#include "testutil.h"

/* The mask is the plane S(u, w) = (A w, -A u, 0): control points at the Greville abscissae
 * of the knots, on a linear function, which a B-spline reproduces exactly (linear
 * precision). So the closest point of p is (u, w) = (-p_y / A, p_x / A), at distance
 * |p_z|, whatever fit_mouth.c computes. A is not 1, so lengths in eye distances are. */
#define A 0.0137

static fsp_mask plane;
static tool_detection det;

/* The inner lip points 60-67 in (u, w): the corner at the subject's right (small w), the
 * upper lip 61-63 (smaller u) to the other corner 64, the lower lip 65-67 back. */
static double lips[8][2];

static void greville(const fsp_real *knots, int n, double *g)
{
    int i;
    for (i = 0; i < n; i++)
        g[i] = (knots[i + 1] + knots[i + 2] + knots[i + 3]) / 3;
}

/* Point k of d at (u, w) on the plane (its grid position is not used by the trim). */
static void put(tool_detection *d, int k, double u, double w)
{
    d->p68[k][0] = d->p68[k][1] = 0;
    d->p68[k][2] = A * w;
    d->p68[k][3] = -A * u;
    d->p68[k][4] = 0;
}

/* A plane mask with the canonical trims, and a dlib detection on it with the eyes at
 * (u, w) = (4, 5) and (4, 8) (eye distance 3 A) and the inner lips round an opening about
 * the canonical mouth (7, 6.5): 2.4 spans wide, 0.6 high. */
static int setup(void **state)
{
    double gu[FSP_MASK_ROWS], gw[FSP_MASK_COLS];
    int r, c, k;
    (void)state;
    fsp_mask_init(&plane);
    greville(fsp_mask_knots_u(), FSP_MASK_ROWS, gu);
    greville(fsp_mask_knots_w(), FSP_MASK_COLS, gw);
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++) {
            plane.cp[r][c][0] = A * gw[c];
            plane.cp[r][c][1] = -A * gu[r];
        }
    fsp_mask_default_trims(&plane);
    memset(&det, 0, sizeof det);
    det.used = TOOL_DETECTOR_DLIB;
    det.has68 = 1;
    det.view_dir[2] = 1;
    for (k = 0; k < 6; k++) {
        double a = 6.283185307179586 * k / 6;
        put(&det, 36 + k, 4 + 0.2 * sin(a), 5 + 0.4 * cos(a));
        put(&det, 42 + k, 4 + 0.2 * sin(a), 8 + 0.4 * cos(a));
    }
    for (k = 0; k < 8; k++) {
        double a = 3.141592653589793 * k / 4;
        lips[k][0] = 7 - 0.3 * sin(a);
        lips[k][1] = 6.5 - 1.2 * cos(a);
        put(&det, 60 + k, lips[k][0], lips[k][1]);
    }
    return 0;
}

/* The trim fit_mouth_trim is called with `d` and `open` on a copy of the plane: the mask
 * must be the plane unchanged, byte for byte, and the report say open, not inner, `note`. */
static void keeps_canonical(const tool_detection *d, int open, const char *note)
{
    static fsp_mask m;
    fit_mouth_report rep;
    m = plane;
    test_poison(&rep, sizeof rep);
    fit_mouth_trim(&m, d, open, &rep);
    assert_memory_equal(&m, &plane, sizeof m);
    assert_int_equal(rep.open, open);
    assert_int_equal(rep.inner, 0);
    assert_string_equal(rep.note, note);
}

static int mouth_slot(const fsp_mask *m)
{
    int k;
    for (k = 0; k < m->ntrims; k++)
        if (!strcmp(m->trims[k].name, "mouth"))
            return k;
    return -1;
}

static void trim_follows_the_inner_lips_at_their_closest_points(void **state)
{
    static fsp_mask m;
    fit_mouth_report rep;
    int k, slot = mouth_slot(&plane);
    (void)state;
    /* off the plane by a lip's thickness in front and behind: the closest point is the
     * foot on the plane all the same */
    det.p68[61][4] = 0.1 * 3 * A;
    det.p68[66][4] = -0.1 * 3 * A;
    m = plane;
    test_poison(&rep, sizeof rep);
    fit_mouth_trim(&m, &det, 1, &rep);
    det.p68[61][4] = det.p68[66][4] = 0;
    assert_int_equal(rep.open, 1);
    assert_int_equal(rep.inner, 1);
    assert_string_equal(rep.note, "");
    assert_true(slot >= 0);
    assert_string_equal(m.trims[slot].name, "mouth");
    assert_int_equal(m.trims[slot].n, 8 * FIT_MOUTH_STEPS);
    for (k = 0; k < 8; k++) {
        assert_near(rep.uw[k][0], lips[k][0], 1e-9);
        assert_near(rep.uw[k][1], lips[k][1], 1e-9);
        assert_near(rep.distance[k], k == 1 || k == 6 ? 0.1 : 0, 1e-9);
        /* the spline passes through the points: vertex k * steps (mask.h) */
        assert_near(m.trims[slot].uw[k * FIT_MOUTH_STEPS][0], lips[k][0], 1e-9);
        assert_near(m.trims[slot].uw[k * FIT_MOUTH_STEPS][1], lips[k][1], 1e-9);
    }
    /* the rest of the mask as it was: control points, the eyes' trims */
    assert_memory_equal(m.cp, plane.cp, sizeof m.cp);
    for (k = 0; k < m.ntrims; k++)
        if (k != slot)
            assert_memory_equal(&m.trims[k], &plane.trims[k], sizeof m.trims[k]);
    /* the canonical lens it replaced is another polygon */
    assert_true(memcmp(&m.trims[slot], &plane.trims[slot], sizeof m.trims[slot]) != 0);
}

static void closed_mouth_is_left_alone(void **state)
{
    (void)state;
    keeps_canonical(&det, 0, "");
}

static void open_mouth_without_the_68_points_keeps_the_canonical_trim(void **state)
{
    static tool_detection geo;
    static fsp_mask m;
    fit_mouth_report rep;
    (void)state;
    keeps_canonical(NULL, 1, "no inner lip points");
    geo = det;
    geo.has68 = 0;
    keeps_canonical(&geo, 1, "no inner lip points");
    geo = det;
    geo.used = TOOL_DETECTOR_GEOMETRIC;
    keeps_canonical(&geo, 1, "no inner lip points");
    /* a mask with no trim named mouth: nothing to replace */
    m = plane;
    m.ntrims = mouth_slot(&plane);
    fit_mouth_trim(&m, &det, 1, &rep);
    assert_int_equal(rep.inner, 0);
    assert_string_equal(rep.note, "the mask has no mouth trim");
    assert_int_equal(m.ntrims, mouth_slot(&plane));
}

static void open_mouth_without_an_eye_distance_keeps_the_canonical_trim(void **state)
{
    static tool_detection d;
    int k, q;
    (void)state;
    d = det;
    for (k = 0; k < 6; k++)
        for (q = 2; q < 5; q++)
            d.p68[42 + k][q] = d.p68[36 + k][q];
    keeps_canonical(&d, 1, "no eye distance");
    /* a view direction of zero: tool_mouth_open measures nothing */
    d = det;
    d.view_dir[2] = 0;
    keeps_canonical(&d, 1, "no eye distance");
}

static void inner_lip_point_off_the_surface_keeps_the_canonical_trim(void **state)
{
    static tool_detection d;
    static fsp_mask m;
    fit_mouth_report rep;
    int k;
    (void)state;
    for (k = 0; k < 8; k++) {
        /* just beyond FIT_MOUTH_FAR eye distances, in front or behind */
        d = det;
        d.p68[60 + k][4] = (k % 2 ? 1.02 : -1.02) * FIT_MOUTH_FAR * 3 * A;
        keeps_canonical(&d, 1, "an inner lip point lies off the surface");
        /* not a number */
        d.p68[60 + k][4] = NAN;
        keeps_canonical(&d, 1, "an inner lip point lies off the surface");
    }
    /* just within it: the trim follows */
    d = det;
    d.p68[63][4] = 0.98 * FIT_MOUTH_FAR * 3 * A;
    m = plane;
    fit_mouth_trim(&m, &d, 1, &rep);
    assert_int_equal(rep.inner, 1);
    assert_near(rep.distance[3], 0.98 * FIT_MOUTH_FAR, 1e-9);
}

static void inner_lips_out_of_order_keep_the_canonical_trim(void **state)
{
    static tool_detection d;
    static const struct {
        int k;
        double u, w;
    } moves[] = {
        { 62, 6.7, 5.2 }, /* the upper middle left of the corner 60 */
        { 62, 6.7, 7.8 }, /* right of the corner 64 */
        { 66, 7.3, 5.2 }, /* the lower middle left of 60 */
        { 66, 7.3, 7.8 }, /* right of 64 */
        { 61, 7.5, 5.65 }, /* an upper lip point below its lower one (67) */
        { 62, 7.5, 6.5 }, /* (66) */
        { 63, 7.5, 7.35 }, /* (65) */
        { 65, 6.5, 7.35 }, /* a lower lip point above its upper one (63) */
        { 64, 7.0, 5.0 }, /* the corners swapped */
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof moves / sizeof moves[0]; i++) {
        d = det;
        put(&d, moves[i].k, moves[i].u, moves[i].w);
        if (moves[i].k == 64)
            put(&d, 60, 7.0, 8.0);
        keeps_canonical(&d, 1, "the inner lips are out of order");
    }
}

static void inner_lips_that_cross_keep_the_canonical_trim(void **state)
{
    static tool_detection d;
    (void)state;
    /* 61 and 63 swapped: in order by every test above (the corners and the middles in w,
     * each upper point above its lower one), but the upper lip runs right and back left,
     * so its first and last spans cross */
    d = det;
    put(&d, 61, lips[3][0], lips[3][1]);
    put(&d, 63, lips[1][0], lips[1][1]);
    keeps_canonical(&d, 1, "the inner lips' outline crosses itself");
}

/* Inner lips on the domain's lower edge: the lower lip 65-67 at u = 10, the corners and
 * the upper lip above it. Every point lies on the surface and in order, but the spline
 * leaving 65 runs on towards larger u (its tangent there points from 64 to 66), past the
 * domain: the canonical trim, and the note says why. */
static void inner_lips_past_the_domain_keep_the_canonical_trim(void **state)
{
    static tool_detection d;
    static const double at[8][2] = {{9.7, 5.3}, {9.5, 5.7}, {9.5, 6.5}, {9.5, 7.3},
                                    {9.7, 7.7}, {10, 7.3},  {10, 6.5},  {10, 5.7}};
    int k;
    (void)state;
    d = det;
    for (k = 0; k < 8; k++)
        put(&d, 60 + k, at[k][0], at[k][1]);
    keeps_canonical(&d, 1, "the inner lips' outline leaves the mask's domain");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(trim_follows_the_inner_lips_at_their_closest_points, setup),
        cmocka_unit_test_setup(closed_mouth_is_left_alone, setup),
        cmocka_unit_test_setup(open_mouth_without_the_68_points_keeps_the_canonical_trim, setup),
        cmocka_unit_test_setup(open_mouth_without_an_eye_distance_keeps_the_canonical_trim, setup),
        cmocka_unit_test_setup(inner_lip_point_off_the_surface_keeps_the_canonical_trim, setup),
        cmocka_unit_test_setup(inner_lips_out_of_order_keep_the_canonical_trim, setup),
        cmocka_unit_test_setup(inner_lips_that_cross_keep_the_canonical_trim, setup),
        cmocka_unit_test_setup(inner_lips_past_the_domain_keep_the_canonical_trim, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
