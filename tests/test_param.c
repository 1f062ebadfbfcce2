/* tests/test_param.c — equidistant, chord-length and pinned parameters. */
#include <math.h>
#include <string.h>

#include "testutil.h"

static fsp_scan scan;
static fsp_params params, eq;

static void plane_grid(fsp_scan *s, int rows, int cols, const double *xs, const double *ys)
{
    int g, h;
    fsp_scan_reset(s, rows, cols);
    for (g = 0; g < rows; g++)
        for (h = 0; h < cols; h++) {
            int i = g * cols + h;
            s->xyz[i][0] = xs[h];
            s->xyz[i][1] = ys[g];
            s->xyz[i][2] = 0;
            s->valid[i] = 1;
        }
}

static void equidistant_spans_the_whole_domain(void **state)
{
    int g, h;
    (void)state;
    fsp_scan_reset(&scan, 11, 14);
    test_poison(params.uw, sizeof params.uw[0] * 11 * 14);
    params.rows = params.cols = -1;
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    assert_true(params.separable);
    for (g = 0; g < 11; g++)
        for (h = 0; h < 14; h++) {
            assert_near(params.uw[g * 14 + h][0], (double)g, 1e-15); /* 10 g / 10 */
            assert_near(params.uw[g * 14 + h][1], (double)h, 1e-15); /* 13 h / 13 */
        }
}

static void chord_length_follows_the_spacing_of_the_samples(void **state)
{
    /* x_h = h², y_g = -g³ on a plane: normalised cumulative chord length is h²/(C-1)²
     * across and g³/(R-1)³ down, for every row and column alike. */
    double xs[9], ys[7];
    int g, h;
    (void)state;
    for (h = 0; h < 9; h++)
        xs[h] = h * h;
    for (g = 0; g < 7; g++)
        ys[g] = -g * g * g;
    plane_grid(&scan, 7, 9, xs, ys);
    assert_ok(fsp_param_chord(&params, &scan), NULL);
    assert_true(params.separable);
    for (h = 0; h < 9; h++)
        assert_near(params.w_col[h], 13.0 * h * h / 64.0, 1e-12);
    for (g = 0; g < 7; g++)
        assert_near(params.u_row[g], 10.0 * g * g * g / 216.0, 1e-12);
}

static void chord_on_a_uniform_grid_equals_equidistant_even_with_gaps(void **state)
{
    double xs[20], ys[15];
    int i;
    (void)state;
    for (i = 0; i < 20; i++)
        xs[i] = 0.5 * i;
    for (i = 0; i < 15; i++)
        ys[i] = -0.25 * i;
    plane_grid(&scan, 15, 20, xs, ys);
    for (i = 0; i < 15 * 20; i += 7)
        scan.valid[i] = 0;
    assert_ok(fsp_param_chord(&params, &scan), NULL);
    assert_ok(fsp_param_equidistant(&eq, &scan), NULL);
    for (i = 0; i < 20; i++)
        assert_near(params.w_col[i], eq.w_col[i], 1e-12);
    for (i = 0; i < 15; i++)
        assert_near(params.u_row[i], eq.u_row[i], 1e-12);
}

static void chord_of_a_grid_without_valid_neighbours_is_degenerate(void **state)
{
    (void)state;
    fsp_scan_reset(&scan, 5, 5); /* nothing valid */
    params.rows = -99;
    assert_result(fsp_param_chord(&params, &scan), FSP_E_DEGENERATE, NULL);
    assert_int_equal(params.rows, -99);
}

static void parameters_fit_memory_sized_by_the_grid(void **state)
{
    /* 11 x 14 (u, w) pairs of 16 bytes, and a row and a column value of 8 bytes more per
     * line, with up to 15 bytes of alignment slack; given at an odd address. */
    static unsigned char mem[1 + 16 * 11 * 14 + 8 * (11 + 14) + 15];
    size_t need = fsp_params_bytes(11, 14);
    fsp_params small;
    int g;
    (void)state;
    assert_true(need >= 16 * 11 * 14 + 8 * (11 + 14) && need <= sizeof mem - 1);
    assert_ok(fsp_params_init(&small, 11, 14, mem + 1, need), NULL);
    fsp_scan_reset(&scan, 11, 14);
    assert_ok(fsp_param_equidistant(&small, &scan), NULL);
    for (g = 0; g < 11; g++)
        assert_near(small.uw[g * 14 + 13][0], (double)g, 1e-15);
    assert_near(small.w_col[13], 13.0, 1e-15);
    assert_near(small.u_row[10], 10.0, 1e-15);
}

static void parameters_reject_a_grid_larger_than_their_memory(void **state)
{
    static unsigned char mem[4096];
    fsp_params small;
    fsp_landmarks lm;
    (void)state;
    assert_ok(fsp_params_init(&small, 10, 14, mem, sizeof mem), NULL);
    fsp_scan_reset(&scan, 11, 14);
    small.kind = FSP_PARAM_CHORD;
    assert_result(fsp_param_equidistant(&small, &scan), FSP_E_BUFFER, NULL);
    fsp_scan_reset(&scan, 10, 15);
    assert_result(fsp_param_chord(&small, &scan), FSP_E_BUFFER, NULL);
    lm.row[FSP_RIGHT_EYE] = lm.row[FSP_LEFT_EYE] = 3;
    lm.row[FSP_RIGHT_MOUTH] = lm.row[FSP_LEFT_MOUTH] = 6;
    lm.col[FSP_RIGHT_EYE] = lm.col[FSP_RIGHT_MOUTH] = 5;
    lm.col[FSP_LEFT_EYE] = lm.col[FSP_LEFT_MOUTH] = 9;
    assert_result(fsp_param_pinned(&small, &scan, &lm, NULL), FSP_E_BUFFER, NULL);
    assert_int_equal(small.rows, 0); /* untouched: still the empty set init made */
    assert_int_equal(small.kind, FSP_PARAM_CHORD);
}

static void params_init_rejects_bad_sizes_and_short_memory(void **state)
{
    static unsigned char mem[4096];
    fsp_params p;
    (void)state;
    p.rows = -5;
    assert_int_equal(fsp_params_bytes(0, 4), 0);
    assert_int_equal(fsp_params_bytes(4, 513), 0);
    assert_int_equal(fsp_params_bytes(513, 4), 0);
    assert_result(fsp_params_init(&p, 0, 4, mem, sizeof mem), FSP_E_RANGE, NULL);
    assert_result(fsp_params_init(&p, 4, 513, mem, sizeof mem), FSP_E_RANGE, NULL);
    assert_result(fsp_params_init(&p, 4, 4, NULL, sizeof mem), FSP_E_BUFFER, NULL);
    assert_result(fsp_params_init(&p, 4, 4, mem, fsp_params_bytes(4, 4) - 1), FSP_E_BUFFER, NULL);
    assert_result(fsp_params_init(&p, 20, 20, mem, sizeof mem), FSP_E_BUFFER, NULL);
    assert_int_equal(p.rows, -5);
}

static fsp_landmarks tilted(void)
{
    fsp_landmarks lm;
    lm.row[FSP_RIGHT_EYE] = 30;
    lm.col[FSP_RIGHT_EYE] = 40;
    lm.row[FSP_LEFT_EYE] = 34;
    lm.col[FSP_LEFT_EYE] = 70;
    lm.row[FSP_RIGHT_MOUTH] = 60;
    lm.col[FSP_RIGHT_MOUTH] = 45;
    lm.row[FSP_LEFT_MOUTH] = 62;
    lm.col[FSP_LEFT_MOUTH] = 66;
    return lm;
}

static void pinned_maps_each_landmark_to_its_greville_values(void **state)
{
    /* Landmarks on grid nodes: their samples get exactly (u, w) = (r - 1, c - 1) of the
     * control points (row, col) (5, 6) (5, 9) (8, 6) (8, 9). */
    fsp_landmarks lm = tilted();
    const double want[4][2] = { { 4, 5 }, { 4, 8 }, { 7, 5 }, { 7, 8 } };
    fsp_diag d;
    int f;
    (void)state;
    fsp_scan_reset(&scan, 100, 110);
    assert_ok(fsp_param_pinned(&params, &scan, &lm, &d), &d);
    assert_false(params.separable);
    for (f = 0; f < 4; f++) {
        int i = (int)lm.row[f] * 110 + (int)lm.col[f];
        assert_near(params.uw[i][0], want[f][0], 1e-12);
        assert_near(params.uw[i][1], want[f][1], 1e-12);
    }
}

static void pinned_rows_and_columns_are_strictly_monotone_and_span_the_domain(void **state)
{
    fsp_landmarks lm = tilted();
    int g, h;
    (void)state;
    fsp_scan_reset(&scan, 100, 110);
    assert_ok(fsp_param_pinned(&params, &scan, &lm, NULL), NULL);
    for (g = 0; g < 100; g++) {
        assert_near(params.uw[g * 110][1], 0, 1e-15);
        assert_near(params.uw[g * 110 + 109][1], 13, 1e-12);
        for (h = 1; h < 110; h++)
            assert_true(params.uw[g * 110 + h][1] > params.uw[g * 110 + h - 1][1]);
    }
    for (h = 0; h < 110; h++) {
        assert_near(params.uw[h][0], 0, 1e-15);
        assert_near(params.uw[99 * 110 + h][0], 10, 1e-12);
        for (g = 1; g < 100; g++)
            assert_true(params.uw[g * 110 + h][0] > params.uw[(g - 1) * 110 + h][0]);
    }
}

static void pinned_is_separable_when_features_are_level_and_aligned(void **state)
{
    fsp_landmarks lm = tilted();
    (void)state;
    lm.row[FSP_LEFT_EYE] = lm.row[FSP_RIGHT_EYE];
    lm.row[FSP_LEFT_MOUTH] = lm.row[FSP_RIGHT_MOUTH];
    lm.col[FSP_RIGHT_MOUTH] = lm.col[FSP_RIGHT_EYE];
    lm.col[FSP_LEFT_MOUTH] = lm.col[FSP_LEFT_EYE];
    fsp_scan_reset(&scan, 100, 110);
    assert_ok(fsp_param_pinned(&params, &scan, &lm, NULL), NULL);
    assert_true(params.separable);
    assert_near(params.u_row[30], 4, 1e-12);
    assert_near(params.w_col[70], 8, 1e-12);
    assert_near(params.uw[55 * 110 + 70][0], params.u_row[55], 0);
}

static void pinned_rejects_landmarks_that_are_not_a_face(void **state)
{
    fsp_landmarks lm = tilted();
    fsp_diag d;
    (void)state;
    fsp_scan_reset(&scan, 100, 110);
    lm.col[FSP_LEFT_EYE] = 20; /* left eye on the right of the right eye */
    params.rows = -5;
    assert_result(fsp_param_pinned(&params, &scan, &lm, &d), FSP_E_LANDMARKS, &d);
    assert_int_equal(params.rows, -5);
    lm = tilted();
    lm.row[FSP_RIGHT_MOUTH] = 10; /* mouth above the eyes */
    assert_result(fsp_param_pinned(&params, &scan, &lm, &d), FSP_E_LANDMARKS, &d);
    lm = tilted();
    lm.col[FSP_LEFT_MOUTH] = 110; /* outside the grid */
    assert_result(fsp_param_pinned(&params, &scan, &lm, &d), FSP_E_LANDMARKS, &d);
    assert_string_equal(d.field, "left_mouth");
}

static void kind_names_round_trip(void **state)
{
    fsp_param_kind k;
    (void)state;
    assert_ok(fsp_param_kind_parse("chord", &k), NULL);
    assert_int_equal(k, FSP_PARAM_CHORD);
    assert_string_equal(fsp_param_kind_name(FSP_PARAM_PINNED), "pinned");
    assert_result(fsp_param_kind_parse("uniform", &k), FSP_E_UNKNOWN_NAME, NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(equidistant_spans_the_whole_domain),
        cmocka_unit_test(parameters_fit_memory_sized_by_the_grid),
        cmocka_unit_test(parameters_reject_a_grid_larger_than_their_memory),
        cmocka_unit_test(params_init_rejects_bad_sizes_and_short_memory),
        cmocka_unit_test(chord_length_follows_the_spacing_of_the_samples),
        cmocka_unit_test(chord_on_a_uniform_grid_equals_equidistant_even_with_gaps),
        cmocka_unit_test(chord_of_a_grid_without_valid_neighbours_is_degenerate),
        cmocka_unit_test(pinned_maps_each_landmark_to_its_greville_values),
        cmocka_unit_test(pinned_rows_and_columns_are_strictly_monotone_and_span_the_domain),
        cmocka_unit_test(pinned_is_separable_when_features_are_level_and_aligned),
        cmocka_unit_test(pinned_rejects_landmarks_that_are_not_a_face),
        cmocka_unit_test(kind_names_round_trip),
    };
    test_scan_alloc(&scan, FSP_SCAN_MAX_ROWS, FSP_SCAN_MAX_COLS);
    test_params_alloc(&params, FSP_SCAN_MAX_ROWS, FSP_SCAN_MAX_COLS);
    test_params_alloc(&eq, FSP_SCAN_MAX_ROWS, FSP_SCAN_MAX_COLS);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
