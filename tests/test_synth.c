/* tests/test_synth.c — the built-in synthetic face. */
#include <math.h>
#include <string.h>

#include "testutil.h"

static fsp_scan a, b;

static void synthetic_face_samples_the_analytic_surface_on_its_grid(void **state)
{
    fsp_landmarks lm;
    fsp_synth_desc d = { 40, 50, 0, 0, 0 };
    int g, h;
    (void)state;
    assert_ok(fsp_synth_face(&a, &lm, &d), NULL);
    assert_int_equal(a.rows, 40);
    assert_int_equal(a.cols, 50);
    assert_true(a.has_color);
    for (g = 0; g < 40; g += 3)
        for (h = 0; h < 50; h += 7) {
            fsp_real p[3];
            const fsp_real *q = a.xyz[g * 50 + h];
            fsp_synth_point(fsp_synth_row_y(40, g), fsp_synth_col_theta(50, h), p);
            assert_near(q[0], p[0], 1e-15);
            assert_near(q[1], p[1], 1e-15);
            assert_near(q[2], p[2], 1e-15);
            /* The scanner is a cylinder around y: radius from the axis is positive and
             * the y coordinate is the row's height. */
            assert_true(q[0] * q[0] + q[2] * q[2] > 0.01 * 0.01);
            assert_near(q[1], 0.13 - 0.26 * g / 39.0, 1e-15);
        }
    /* The subject's right (column 0 side) has negative x; the face looks along +z. */
    assert_true(a.xyz[20 * 50 + 5][0] < 0);
    assert_true(a.xyz[20 * 50 + 25][2] > 0.09);
}

static void landmarks_are_a_face_and_the_eyes_are_sockets(void **state)
{
    fsp_landmarks lm;
    fsp_real eye[3], cheek[3];
    (void)state;
    assert_ok(fsp_synth_face(&a, &lm, NULL), NULL);
    assert_ok(fsp_landmarks_check(&lm, a.rows, a.cols, NULL), NULL);
    /* Mirror symmetry of the features. */
    assert_near(lm.col[FSP_RIGHT_EYE] + lm.col[FSP_LEFT_EYE], a.cols - 1, 1e-12);
    assert_near(lm.row[FSP_RIGHT_EYE], lm.row[FSP_LEFT_EYE], 0);
    /* The eye centre lies deeper (smaller radius) than the cheek below it. */
    fsp_synth_point(fsp_synth_row_y(a.rows, lm.row[FSP_RIGHT_EYE]),
                    fsp_synth_col_theta(a.cols, lm.col[FSP_RIGHT_EYE]), eye);
    fsp_synth_point(fsp_synth_row_y(a.rows, lm.row[FSP_RIGHT_EYE] + 12),
                    fsp_synth_col_theta(a.cols, lm.col[FSP_RIGHT_EYE]), cheek);
    assert_true(eye[0] * eye[0] + eye[2] * eye[2] < cheek[0] * cheek[0] + cheek[2] * cheek[2]);
}

static void noise_and_missing_samples_are_reproducible_from_the_seed(void **state)
{
    fsp_synth_desc d = { 64, 64, 7, 0.001, 0.2 };
    int i, missing = 0, same = 1;
    (void)state;
    assert_ok(fsp_synth_face(&a, NULL, &d), NULL);
    assert_ok(fsp_synth_face(&b, NULL, &d), NULL);
    for (i = 0; i < 64 * 64; i++) {
        missing += !a.valid[i];
        if (a.valid[i] != b.valid[i] || memcmp(a.xyz[i], b.xyz[i], sizeof a.xyz[i]))
            same = 0;
    }
    assert_true(same);
    assert_true(missing > 0.15 * 4096 && missing < 0.25 * 4096);
    d.seed = 8;
    assert_ok(fsp_synth_face(&b, NULL, &d), NULL);
    assert_true(memcmp(a.xyz, b.xyz, sizeof a.xyz[0] * 4096) != 0);
}

static void bad_synth_parameters_are_range_errors(void **state)
{
    fsp_synth_desc d = { 4, 64, 0, 0, 0 };
    (void)state;
    assert_result(fsp_synth_face(&a, NULL, &d), FSP_E_RANGE, NULL);
    d.rows = 64;
    d.noise = -1;
    assert_result(fsp_synth_face(&a, NULL, &d), FSP_E_RANGE, NULL);
    d.noise = NAN;
    assert_result(fsp_synth_face(&a, NULL, &d), FSP_E_RANGE, NULL);
    d.noise = 0;
    d.missing = 0.9;
    assert_result(fsp_synth_face(&a, NULL, &d), FSP_E_RANGE, NULL);
}

static void synth_face_needs_a_scan_that_holds_the_grid(void **state)
{
    static unsigned char mem[64 * 64 * 37 + 15];
    fsp_synth_desc d = { 64, 65, 0, 0, 0 };
    fsp_scan s;
    (void)state;
    assert_ok(fsp_scan_init(&s, 64, 64, mem, sizeof mem), NULL);
    assert_result(fsp_synth_face(&s, NULL, &d), FSP_E_BUFFER, NULL);
    assert_int_equal(s.cols, 64); /* untouched */
    d.cols = 64;
    assert_ok(fsp_synth_face(&s, NULL, &d), NULL);
    assert_int_equal(fsp_scan_count_valid(&s), 64 * 64);
}

/* The generator is splitmix64: from state 0 its reference implementation (Vigna's
 * splitmix64.c) gives these first four outputs. */
static void splitmix64_gives_the_reference_sequence(void **state)
{
    static const uint64_t want[4] = { 0xe220a8397b1dcdafull, 0x6e789e6aa1b965f4ull,
                                      0x06c45d188009454full, 0xf88bb8a8724c81ecull };
    uint64_t s = 0;
    int i;
    (void)state;
    for (i = 0; i < 4; i++)
        assert_true(fsp_synth_splitmix64(&s) == want[i]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(synthetic_face_samples_the_analytic_surface_on_its_grid),
        cmocka_unit_test(landmarks_are_a_face_and_the_eyes_are_sockets),
        cmocka_unit_test(noise_and_missing_samples_are_reproducible_from_the_seed),
        cmocka_unit_test(bad_synth_parameters_are_range_errors),
        cmocka_unit_test(synth_face_needs_a_scan_that_holds_the_grid),
        cmocka_unit_test(splitmix64_gives_the_reference_sequence),
    };
    test_scan_alloc(&a, FSP_SCAN_MAX_ROWS, FSP_SCAN_MAX_COLS);
    test_scan_alloc(&b, FSP_SCAN_MAX_ROWS, FSP_SCAN_MAX_COLS);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
