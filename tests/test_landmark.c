/* tests/test_landmark.c — characteristic points: `facespline-landmarks 1`, the checks, and
 * the face frame (src/landmark.c). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"


/* Reads from a malloc'd buffer of exactly strlen(text) bytes, no NUL after it. */
static fsp_result read_text(fsp_landmarks *lm, const char *text, fsp_diag *d)
{
    size_t len = strlen(text);
    char *buf = test_exact_copy(text, len);
    fsp_result r = fsp_landmarks_read(lm, buf, len, d);
    free(buf);
    return r;
}

static const char good[] = "facespline-landmarks 1\n"
                           "right_eye 40.5 30.25\n"
                           "left_eye 40 70\n"
                           "right_mouth 80 38\n"
                           "left_mouth 80.125 62\n";

static void landmarks_feature_names_and_control_points_are_the_documented_ones(void **state)
{
    static const char *const names[4] = { "right_eye", "left_eye", "right_mouth", "left_mouth" };
    static const int cps[4][2] = { { 5, 6 }, { 5, 9 }, { 8, 6 }, { 8, 9 } }; /* landmark.h */
    int f, r, c;
    (void)state;
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        assert_string_equal(fsp_feature_name((fsp_feature)f), names[f]);
        fsp_feature_cp((fsp_feature)f, &r, &c);
        assert_int_equal(r, cps[f][0]);
        assert_int_equal(c, cps[f][1]);
        assert_int_equal(c + cps[f ^ 1][1], 15); /* right and left are mirror columns */
    }
}

static void landmarks_read_gives_the_four_features(void **state)
{
    fsp_landmarks lm;
    fsp_diag d;
    (void)state;
    test_poison(&lm, sizeof lm);
    assert_ok(read_text(&lm, good, &d), &d);
    assert_true(lm.row[FSP_RIGHT_EYE] == 40.5 && lm.col[FSP_RIGHT_EYE] == 30.25);
    assert_true(lm.row[FSP_LEFT_EYE] == 40.0 && lm.col[FSP_LEFT_EYE] == 70.0);
    assert_true(lm.row[FSP_RIGHT_MOUTH] == 80.0 && lm.col[FSP_RIGHT_MOUTH] == 38.0);
    assert_true(lm.row[FSP_LEFT_MOUTH] == 80.125 && lm.col[FSP_LEFT_MOUTH] == 62.0);
}

static void landmarks_read_accepts_any_order_comments_blank_lines_and_other_names(void **state)
{
    static const char text[] = "facespline-landmarks 1 # header\n"
                               "\n"
                               "# NAME ROW COL\n"
                               "nose_tip 60 50\n"
                               "a_landmark_name_much_longer_than_any_feature_name_longer_than_64_bytes 1 2\n"
                               "right_eye_corner 41 29\n"
                               "left_mouth 80.125 62  # comment\n"
                               "  right_mouth\t80 38\n"
                               "chin 99 50\n"
                               "left_eye 40 70\n"
                               "right_eye 40.5 30.25";
    fsp_landmarks a, b;
    fsp_diag d;
    (void)state;
    assert_ok(read_text(&a, text, &d), &d);
    assert_ok(read_text(&b, good, &d), &d);
    assert_memory_equal(&a, &b, sizeof a);
}

static void landmarks_read_gives_identical_results_for_crlf_and_lf(void **state)
{
    static const char crlf[] = "facespline-landmarks 1\r\n"
                               "right_eye 40.5 30.25\r\n"
                               "left_eye 40 70\r\n"
                               "\r\n"
                               "right_mouth 80 38\r\n"
                               "left_mouth 80.125 62\r\n";
    fsp_landmarks a, b;
    fsp_diag d;
    (void)state;
    test_poison(&a, sizeof a);
    test_poison(&b, sizeof b);
    assert_ok(read_text(&a, crlf, &d), &d);
    assert_ok(read_text(&b, good, &d), &d);
    assert_memory_equal(&a, &b, sizeof a);
}

static void landmarks_read_never_reads_past_an_unterminated_buffer(void **state)
{
    /* The buffer ends in the middle of "62.5": only "62" is the input. */
    static const char text[] = "facespline-landmarks 1\nright_eye 1 2\nleft_eye 1 4\n"
                               "right_mouth 3 2\nleft_mouth 3 62.5";
    char *buf = test_exact_copy(text, sizeof text - 3);
    fsp_landmarks lm;
    fsp_diag d;
    (void)state;
    assert_ok(fsp_landmarks_read(&lm, buf, sizeof text - 3, &d), &d);
    assert_true(lm.col[FSP_LEFT_MOUTH] == 62.0);
    free(buf);
}

typedef struct bad_row {
    const char *text;
    fsp_result want;
    int line;
    const char *field;
} bad_row;

#define LM_RE "right_eye 40 30\n"
#define LM_LE "left_eye 40 70\n"
#define LM_RM "right_mouth 80 38\n"
#define LM_LM "left_mouth 80 62\n"
#define LM_HEAD "facespline-landmarks 1\n"

static const bad_row bad_rows[] = {
    { "", FSP_E_TRUNCATED, 1, "magic" },
    { "facespline-grid 1\n" LM_RE LM_LE LM_RM LM_LM, FSP_E_MAGIC, 1, "magic" },
    { "facespline-landmarks 2\n" LM_RE LM_LE LM_RM LM_LM, FSP_E_VERSION, 1, "version" },
    { "facespline-landmarks 4294967297\n" LM_RE LM_LE LM_RM LM_LM, FSP_E_VERSION, 1, "version" },
    /* NaN / Inf */
    { LM_HEAD LM_RE "left_eye nan 70\n" LM_RM LM_LM, FSP_E_NOT_FINITE, 3, "row" },
    { LM_HEAD LM_RE LM_LE LM_RM "left_mouth 80 -inf\n", FSP_E_NOT_FINITE, 5, "col" },
    { LM_HEAD "right_eye 1e999 30\n" LM_LE LM_RM LM_LM, FSP_E_NOT_FINITE, 2, "row" },
    /* an unknown landmark's values are still checked */
    { LM_HEAD "nose 1 inf\n" LM_RE LM_LE LM_RM LM_LM, FSP_E_NOT_FINITE, 2, "col" },
    /* syntax: missing or extra values, trailing garbage */
    { LM_HEAD LM_RE "left_eye 40\n" LM_RM LM_LM, FSP_E_SYNTAX, 3, "col" },
    { LM_HEAD LM_RE LM_LE "right_mouth 80 38 1\n" LM_LM, FSP_E_SYNTAX, 4, "right_mouth" },
    { LM_HEAD LM_RE LM_LE LM_RM "left_mouth 80 62x\n", FSP_E_SYNTAX, 5, "col" },
    { LM_HEAD "right_eye forty 30\n" LM_LE LM_RM LM_LM, FSP_E_SYNTAX, 2, "row" },
    /* duplicates: the second occurrence's line */
    { LM_HEAD LM_RE LM_LE LM_RE LM_RM LM_LM, FSP_E_DUPLICATE, 4, "right_eye" },
    { LM_HEAD LM_RE LM_LE LM_RM LM_LM "\n# again\n" LM_LM, FSP_E_DUPLICATE, 8, "left_mouth" },
    /* missing: the diag names the feature; the line is the last one */
    { LM_HEAD LM_LE LM_RM LM_LM, FSP_E_MISSING, 4, "right_eye" },
    { LM_HEAD LM_RE LM_LE LM_LM, FSP_E_MISSING, 4, "right_mouth" },
    { LM_HEAD LM_RE LM_LE LM_RM "left_mouths 80 62\n", FSP_E_MISSING, 5, "left_mouth" },
    { LM_HEAD, FSP_E_MISSING, 1, "right_eye" },
};

static void landmarks_read_rejects_each_row_of_the_bad_input_table_with_its_code_and_line(void **state)
{
    size_t i;
    (void)state;
    for (i = 0; i < sizeof bad_rows / sizeof bad_rows[0]; i++) {
        const bad_row *b = &bad_rows[i];
        fsp_landmarks lm, ref;
        fsp_diag d;
        fsp_result r;
        memset(&d, 0x5a, sizeof d);
        test_poison(&lm, sizeof lm);
        test_poison(&ref, sizeof ref);
        r = read_text(&lm, b->text, &d);
        if (r != b->want || d.line != b->line || strcmp(d.field, b->field) != 0)
            print_error("row %zu: got %s line %d field '%s', want %s line %d field '%s'\n", i,
                        fsp_result_name(r), d.line, d.field, fsp_result_name(b->want), b->line,
                        b->field);
        assert_result(r, b->want, &d);
        assert_int_equal(d.line, b->line);
        assert_string_equal(d.field, b->field);
        assert_memory_equal(&lm, &ref, sizeof lm); /* untouched */
    }
}

static void landmarks_read_rejects_every_truncation_at_a_line_end(void **state)
{
    /* Features in enum order, one per line: a prefix of k + 1 lines (header and k
     * features) lacks feature k, which the diag must name. Only the whole file is valid. */
    size_t i, len = sizeof good - 1;
    int k = 0;
    (void)state;
    for (i = 0; i < len; i++) {
        fsp_landmarks lm;
        fsp_diag d;
        char *prefix;
        if (good[i] != '\n')
            continue;
        if (i + 1 == len)
            break;
        prefix = test_exact_copy(good, i + 1);
        assert_result(fsp_landmarks_read(&lm, prefix, i + 1, &d), FSP_E_MISSING, &d);
        assert_string_equal(d.field, fsp_feature_name((fsp_feature)k));
        assert_int_equal(d.line, k + 1);
        free(prefix);
        k++;
    }
    assert_int_equal(k, 4);
    /* cut inside the header */
    {
        fsp_landmarks lm;
        fsp_diag d;
        char *prefix = test_exact_copy(good, 10);
        assert_result(fsp_landmarks_read(&lm, prefix, 10, &d), FSP_E_MAGIC, &d);
        free(prefix);
    }
}

static void landmarks_write_then_read_gives_bit_identical_values(void **state)
{
    test_rng rng = { 99 };
    int trial, f;
    (void)state;
    for (trial = 0; trial < 200; trial++) {
        fsp_landmarks a, b;
        tool_membuf out = { 0 };
        fsp_diag d;
        char *buf;
        for (f = 0; f < FSP_FEATURE_COUNT; f++) {
            a.row[f] = test_rng_uniform(&rng, 0, 512) * (trial % 2 ? 1.0 : 1e-7);
            a.col[f] = trial % 5 ? test_rng_uniform(&rng, -1e9, 1e9) : (double)f;
        }
        assert_ok(fsp_landmarks_write(&a, tool_membuf_sink, &out), NULL);
        buf = test_exact_copy(out.data, out.len);
        test_poison(&b, sizeof b);
        assert_ok(fsp_landmarks_read(&b, buf, out.len, &d), &d);
        assert_memory_equal(&a, &b, sizeof a);
        free(buf);
        tool_membuf_free(&out);
    }
}

static int failing_sink(void *user, const char *data, size_t len)
{
    (void)user;
    (void)data;
    (void)len;
    return 1;
}

static void landmarks_write_reports_a_failing_sink_as_io(void **state)
{
    fsp_landmarks lm = { { 1, 2, 3, 4 }, { 5, 6, 7, 8 } };
    (void)state;
    assert_int_equal(fsp_landmarks_write(&lm, failing_sink, NULL), FSP_E_IO);
}

/* ---- fsp_landmarks_check ---- */

/* A face in a 100 x 100 grid: eyes on row 40 at columns 30 and 70, mouth corners on row 70
 * at columns 38 and 62. */
static fsp_landmarks face(void)
{
    fsp_landmarks lm;
    lm.row[FSP_RIGHT_EYE] = 40;
    lm.col[FSP_RIGHT_EYE] = 30;
    lm.row[FSP_LEFT_EYE] = 40;
    lm.col[FSP_LEFT_EYE] = 70;
    lm.row[FSP_RIGHT_MOUTH] = 70;
    lm.col[FSP_RIGHT_MOUTH] = 38;
    lm.row[FSP_LEFT_MOUTH] = 70;
    lm.col[FSP_LEFT_MOUTH] = 62;
    return lm;
}

static void expect_rejected(const fsp_landmarks *lm, const char *field)
{
    fsp_diag d;
    memset(&d, 0x5a, sizeof d);
    assert_result(fsp_landmarks_check(lm, 100, 100, &d), FSP_E_LANDMARKS, &d);
    assert_string_equal(d.field, field);
    assert_in_range(d.index, 0, FSP_FEATURE_COUNT - 1); /* the feature the field names */
    assert_string_equal(fsp_feature_name((fsp_feature)d.index), field);
    assert_true(d.message[0] != '\0');
}

static void landmarks_check_accepts_a_face(void **state)
{
    fsp_landmarks lm = face();
    fsp_diag d;
    (void)state;
    assert_ok(fsp_landmarks_check(&lm, 100, 100, &d), &d);
    assert_ok(fsp_landmarks_check(&lm, 100, 100, NULL), NULL);
}

static void landmarks_check_rejects_a_feature_not_strictly_inside_the_grid(void **state)
{
    fsp_landmarks lm;
    (void)state;
    lm = face();
    lm.row[FSP_RIGHT_EYE] = 0.0; /* on the border */
    expect_rejected(&lm, "right_eye");
    lm = face();
    lm.col[FSP_LEFT_MOUTH] = 99.0; /* cols - 1 */
    expect_rejected(&lm, "left_mouth");
    lm = face();
    lm.row[FSP_RIGHT_MOUTH] = 99.5;
    expect_rejected(&lm, "right_mouth");
    lm = face();
    lm.col[FSP_LEFT_EYE] = -3;
    expect_rejected(&lm, "left_eye");
    lm = face();
    lm.row[FSP_LEFT_EYE] = NAN;
    expect_rejected(&lm, "left_eye");
    /* the same face is inside a larger grid but not a smaller one */
    lm = face();
    assert_int_equal(fsp_landmarks_check(&lm, 71, 100, NULL), FSP_E_LANDMARKS);
    assert_int_equal(fsp_landmarks_check(&lm, 72, 71, NULL), FSP_E_LANDMARKS);
    assert_int_equal(fsp_landmarks_check(&lm, 72, 72, NULL), FSP_OK);
}

static void landmarks_check_rejects_the_right_eye_not_left_of_the_left_eye(void **state)
{
    fsp_landmarks lm = face();
    (void)state;
    lm.col[FSP_RIGHT_EYE] = 50; /* right of the left eye's 45; every other rule holds */
    lm.col[FSP_LEFT_EYE] = 45;
    expect_rejected(&lm, "left_eye");
    lm.col[FSP_RIGHT_EYE] = 45; /* equal is not smaller */
    expect_rejected(&lm, "left_eye");
}

static void landmarks_check_rejects_swapped_mouth_corners(void **state)
{
    fsp_landmarks lm = face();
    (void)state;
    lm.col[FSP_RIGHT_MOUTH] = 60;
    lm.col[FSP_LEFT_MOUTH] = 55;
    expect_rejected(&lm, "left_mouth");
}

static void landmarks_check_rejects_the_right_mouth_corner_above_the_right_eye(void **state)
{
    fsp_landmarks lm = face();
    (void)state;
    lm.row[FSP_RIGHT_MOUTH] = 35;
    expect_rejected(&lm, "right_mouth");
}

static void landmarks_check_rejects_the_left_mouth_corner_above_the_left_eye(void **state)
{
    fsp_landmarks lm = face();
    (void)state;
    lm.row[FSP_LEFT_MOUTH] = 40; /* level is not below */
    expect_rejected(&lm, "left_mouth");
}

static void landmarks_check_rejects_an_eye_below_the_other_sides_mouth_corner(void **state)
{
    /* Each corner below its own eye, but the tilted right eye (row 50) is below the left
     * mouth corner (row 45). */
    fsp_landmarks lm = face();
    (void)state;
    lm.row[FSP_RIGHT_EYE] = 50;
    lm.row[FSP_LEFT_EYE] = 20;
    lm.row[FSP_LEFT_MOUTH] = 45;
    expect_rejected(&lm, "right_mouth");
}

static void landmarks_check_rejects_a_right_feature_right_of_a_left_one(void **state)
{
    /* Eyes and mouth each in order, but the right eye (col 40) is right of the left mouth
     * corner (col 35). */
    fsp_landmarks lm = face();
    (void)state;
    lm.col[FSP_RIGHT_EYE] = 40;
    lm.col[FSP_RIGHT_MOUTH] = 10;
    lm.col[FSP_LEFT_MOUTH] = 35;
    expect_rejected(&lm, "left_eye");
}

/* ---- the face frame ---- */

static void frame_pts(fsp_real p[4][3], const fsp_real re[3], const fsp_real le[3],
                      const fsp_real rm[3], const fsp_real lm[3])
{
    memcpy(p[FSP_RIGHT_EYE], re, sizeof p[0]);
    memcpy(p[FSP_LEFT_EYE], le, sizeof p[0]);
    memcpy(p[FSP_RIGHT_MOUTH], rm, sizeof p[0]);
    memcpy(p[FSP_LEFT_MOUTH], lm, sizeof p[0]);
}

static void expect_vec(const fsp_real got[3], double x, double y, double z, double tol)
{
    assert_near(got[0], x, tol);
    assert_near(got[1], y, tol);
    assert_near(got[2], z, tol);
}

static double dot(const fsp_real a[3], const fsp_real b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void expect_orthonormal_right_handed(const fsp_frame *f)
{
    fsp_real c[3];
    assert_near(dot(f->x, f->x), 1.0, 1e-14);
    assert_near(dot(f->y, f->y), 1.0, 1e-14);
    assert_near(dot(f->z, f->z), 1.0, 1e-14);
    assert_near(dot(f->x, f->y), 0.0, 1e-14);
    assert_near(dot(f->x, f->z), 0.0, 1e-14);
    assert_near(dot(f->y, f->z), 0.0, 1e-14);
    c[0] = f->x[1] * f->y[2] - f->x[2] * f->y[1];
    c[1] = f->x[2] * f->y[0] - f->x[0] * f->y[2];
    c[2] = f->x[0] * f->y[1] - f->x[1] * f->y[0];
    assert_near(dot(c, f->z), 1.0, 1e-14); /* z = x cross y */
}

static void frame_of_a_front_facing_face_is_the_world_axes_with_the_eye_distance(void **state)
{
    /* Seen from the front (+z), the subject's right eye is on the viewer's left. */
    static const fsp_real re[3] = { -1, 1, 0 }, le[3] = { 1, 1, 0 }, rm[3] = { -0.5, -1, 0 },
                          lm[3] = { 0.5, -1, 0 };
    fsp_real p[4][3];
    fsp_frame f;
    (void)state;
    frame_pts(p, re, le, rm, lm);
    test_poison(&f, sizeof f);
    assert_ok(fsp_frame_from_points(&f, (const fsp_real(*)[3])p), NULL);
    expect_vec(f.origin, 0, 0, 0, 1e-15);
    expect_vec(f.x, 1, 0, 0, 1e-15);
    expect_vec(f.y, 0, 1, 0, 1e-15);
    expect_vec(f.z, 0, 0, 1, 1e-15);
    assert_near(f.unit, 2.0, 1e-15);
    expect_orthonormal_right_handed(&f);
}

static void frame_follows_a_rotated_scaled_and_moved_face(void **state)
{
    /* The face above turned 90 degrees about z ((x, y, z) -> (-y, x, z)), scaled by 3 and
     * moved by (10, 20, 30): x becomes (0, 1, 0), y (-1, 0, 0), z stays, unit 6. */
    static const fsp_real re[3] = { 7, 17, 30 }, le[3] = { 7, 23, 30 }, rm[3] = { 13, 18.5, 30 },
                          lm[3] = { 13, 21.5, 30 };
    fsp_real p[4][3];
    fsp_frame f;
    (void)state;
    frame_pts(p, re, le, rm, lm);
    assert_ok(fsp_frame_from_points(&f, (const fsp_real(*)[3])p), NULL);
    expect_vec(f.origin, 10, 20, 30, 1e-13);
    expect_vec(f.x, 0, 1, 0, 1e-15);
    expect_vec(f.y, -1, 0, 0, 1e-15);
    expect_vec(f.z, 0, 0, 1, 1e-15);
    assert_near(f.unit, 6.0, 1e-14);
}

static void frame_orthogonalises_y_against_the_eye_line(void **state)
{
    /* Mouth shifted sideways by 1 and forward by 1 (z): the eye midpoint (0, 1, 0) minus
     * the mouth midpoint (1, -1, 1) is (-1, 2, -1); without its x part it is (0, 2, -1),
     * which normalised is y, and z = x cross y = (0, 1, 2) / sqrt(5). */
    static const fsp_real re[3] = { -1, 1, 0 }, le[3] = { 1, 1, 0 }, rm[3] = { 0.5, -1, 1 },
                          lm[3] = { 1.5, -1, 1 };
    fsp_real p[4][3];
    fsp_frame f;
    const double s5 = sqrt(5.0);
    (void)state;
    frame_pts(p, re, le, rm, lm);
    assert_ok(fsp_frame_from_points(&f, (const fsp_real(*)[3])p), NULL);
    expect_vec(f.x, 1, 0, 0, 1e-15);
    expect_vec(f.y, 0, 2 / s5, -1 / s5, 1e-15);
    expect_vec(f.z, 0, 1 / s5, 2 / s5, 1e-15);
    expect_vec(f.origin, 0.5, 0, 0.5, 1e-15);
    assert_near(f.unit, 2.0, 1e-15);
    expect_orthonormal_right_handed(&f);
}

static void frame_vector_to_world_undoes_vector_to_local_for_random_faces(void **state)
{
    test_rng rng = { 5 };
    int trial, i, k;
    (void)state;
    for (trial = 0; trial < 100; trial++) {
        fsp_real p[4][3], v[3], loc[3], back[3], e[3], ex[3];
        fsp_frame f;
        for (i = 0; i < 4; i++)
            for (k = 0; k < 3; k++)
                p[i][k] = test_rng_uniform(&rng, -10, 10);
        assert_ok(fsp_frame_from_points(&f, (const fsp_real(*)[3])p), NULL);
        expect_orthonormal_right_handed(&f);
        for (k = 0; k < 3; k++) {
            e[k] = p[FSP_LEFT_EYE][k] - p[FSP_RIGHT_EYE][k];
            v[k] = test_rng_uniform(&rng, -5, 5);
        }
        assert_near(f.unit, sqrt(dot(e, e)), 1e-12);
        /* one frame unit along x is the eye-to-eye vector itself */
        fsp_frame_vector_to_world(&f, (const fsp_real[3]){ 1, 0, 0 }, ex);
        expect_vec(ex, e[0], e[1], e[2], 1e-12);
        fsp_frame_vector_to_local(&f, v, loc);
        fsp_frame_vector_to_world(&f, loc, back);
        expect_vec(back, v[0], v[1], v[2], 1e-12);
        fsp_frame_vector_to_world(&f, v, loc);
        fsp_frame_vector_to_local(&f, loc, back);
        expect_vec(back, v[0], v[1], v[2], 1e-12);
        /* the output may alias the input */
        memcpy(back, v, sizeof v);
        fsp_frame_vector_to_local(&f, back, back);
        fsp_frame_vector_to_world(&f, back, back);
        expect_vec(back, v[0], v[1], v[2], 1e-12);
    }
}

static void frame_rejects_coinciding_eyes_and_a_mouth_on_the_eye_line(void **state)
{
    static const fsp_real re[3] = { -1, 1, 0 }, le[3] = { 1, 1, 0 }, rm[3] = { -0.5, -1, 0 },
                          lm[3] = { 0.5, -1, 0 }, on_line_r[3] = { -3, 1, 0 },
                          on_line_l[3] = { 5, 1, 0 }, nan3[3] = { NAN, 0, 0 };
    fsp_real p[4][3];
    fsp_frame f, ref;
    (void)state;
    test_poison(&f, sizeof f);
    test_poison(&ref, sizeof ref);
    frame_pts(p, re, re, rm, lm);
    assert_int_equal(fsp_frame_from_points(&f, (const fsp_real(*)[3])p), FSP_E_DEGENERATE);
    frame_pts(p, re, le, on_line_r, on_line_l); /* mouth midpoint (1, 1, 0) is on the line */
    assert_int_equal(fsp_frame_from_points(&f, (const fsp_real(*)[3])p), FSP_E_DEGENERATE);
    frame_pts(p, re, le, le, re); /* mouth midpoint (0, 1, 0) is the eye midpoint */
    assert_int_equal(fsp_frame_from_points(&f, (const fsp_real(*)[3])p), FSP_E_DEGENERATE);
    frame_pts(p, nan3, le, rm, lm);
    assert_int_equal(fsp_frame_from_points(&f, (const fsp_real(*)[3])p), FSP_E_DEGENERATE);
    frame_pts(p, re, le, nan3, lm);
    assert_int_equal(fsp_frame_from_points(&f, (const fsp_real(*)[3])p), FSP_E_DEGENERATE);
    assert_memory_equal(&f, &ref, sizeof f); /* untouched */
}

static void landmarks_check_rejects_two_points_closer_than_the_minimum_spacing(void **state)
{
    /* Mouth corners at columns 50 and 50 + x on row 70: apart by x samples. Exactly the
     * minimum passes; a hair less, or four points within a millionth of a sample (which
     * pass every ordering test), is refused naming the second point and the distance. */
    fsp_landmarks lm = face();
    fsp_diag d;
    int f;
    (void)state;
    lm.col[FSP_RIGHT_MOUTH] = 50;
    lm.col[FSP_LEFT_MOUTH] = 50 + FSP_LANDMARK_MIN_SPACING;
    assert_ok(fsp_landmarks_check(&lm, 100, 100, &d), &d);
    lm.col[FSP_LEFT_MOUTH] = 50 + 0.999 * FSP_LANDMARK_MIN_SPACING;
    expect_rejected(&lm, "left_mouth");
    assert_result(fsp_landmarks_check(&lm, 100, 100, &d), FSP_E_LANDMARKS, &d);
    assert_non_null(strstr(d.message, "right_mouth and left_mouth are 2.997 samples apart"));
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        lm.row[f] = 40 + 1e-6 * (f / 2);
        lm.col[f] = 45 + 1e-6 * (f % 2);
    }
    assert_result(fsp_landmarks_check(&lm, 100, 100, &d), FSP_E_LANDMARKS, &d);
    assert_string_equal(d.field, "left_eye");
    assert_non_null(strstr(d.message, "right_eye and left_eye are 1e-06 samples apart"));
}

/* ---- the face frame with the grid's up ---- */

#define DEG (3.14159265358979323846 / 180.0)

/* The face of frame_of_a_front_facing_face_is_the_world_axes_with_the_eye_distance (its
 * four points' y is (0, 1, 0)), turned by R = R_z(roll) R_x(pitch): pitched about the eye
 * line (the face looking down for a positive pitch), then rolled about the view axis. */
static void turned_face(fsp_real p[4][3], double pitch, double roll)
{
    static const fsp_real face[4][3] = { { -1, 1, 0 }, { 1, 1, 0 }, { -0.5, -1, 0 }, { 0.5, -1, 0 } };
    double cp = cos(pitch), sp = sin(pitch), cr = cos(roll), sr = sin(roll);
    int i;
    for (i = 0; i < 4; i++) {
        double x = face[i][0], y = cp * face[i][1] - sp * face[i][2], z = sp * face[i][1] + cp * face[i][2];
        p[i][0] = cr * x - sr * y;
        p[i][1] = sr * x + cr * y;
        p[i][2] = z;
    }
}

static void frame_up_is_the_grids_up_for_a_face_pitched_in_its_grid(void **state)
{
    /* Pitched by b about the eye line, the four points' y is (0, cos b, sin b); with the up
     * (0, 1, 0), of any length, y is that up and z the view axis, origin and unit unchanged. */
    static const double pitch[] = { -30, -10, 5, 20, 44 };
    static const fsp_real up[3] = { 0, 2.5, 0 };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof pitch / sizeof pitch[0]; i++) {
        fsp_real p[4][3];
        fsp_frame f, old;
        double b = pitch[i] * DEG;
        turned_face(p, b, 0);
        test_poison(&f, sizeof f);
        assert_ok(fsp_frame_from_points_up(&f, (const fsp_real(*)[3])p, up), NULL);
        assert_ok(fsp_frame_from_points(&old, (const fsp_real(*)[3])p), NULL);
        expect_vec(f.x, 1, 0, 0, 1e-15);
        expect_vec(f.y, 0, 1, 0, 1e-15);
        expect_vec(f.z, 0, 0, 1, 1e-15);
        expect_vec(f.origin, 0, 0, 0, 1e-15);
        assert_near(f.unit, 2.0, 1e-15);
        expect_orthonormal_right_handed(&f);
        expect_vec(old.y, 0, cos(b), sin(b), 1e-15); /* the four points' y pitches with the face */
    }
}

static void frame_up_follows_the_eyes_of_a_rolled_face(void **state)
{
    /* Pitched by 20 degrees and rolled by r: x is the eye line (cos r, sin r, 0), y the up
     * without its part along x, cos r (-sin r, cos r, 0) normalised, z the view axis. */
    static const double roll[] = { -60, -30, 15, 30, 80 };
    static const fsp_real up[3] = { 0, 1, 0 };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof roll / sizeof roll[0]; i++) {
        fsp_real p[4][3];
        fsp_frame f;
        double r = roll[i] * DEG;
        turned_face(p, 20 * DEG, r);
        assert_ok(fsp_frame_from_points_up(&f, (const fsp_real(*)[3])p, up), NULL);
        expect_vec(f.x, cos(r), sin(r), 0, 1e-15);
        expect_vec(f.y, -sin(r), cos(r), 0, 1e-14);
        expect_vec(f.z, 0, 0, 1, 1e-14);
        assert_near(f.unit, 2.0, 1e-14);
        expect_orthonormal_right_handed(&f);
    }
}

static void frame_up_turns_to_the_four_points_y_beyond_its_angles(void **state)
{
    /* Pitched by b, the four points' y is (0, cos b, sin b), b from the up. To 45 degrees y
     * is the up; from 75 on it is the four points' y; between, it is turned from the up
     * towards theirs by b (b - 45) / 30: by 30 degrees at b = 60. */
    static const struct {
        double pitch, want; /* degrees: the pitch of the face, y's turn from the up */
    } cases[] = {
        { 45, 0 }, { 60, 30 }, { -60, -30 }, { 75, 75 }, { 80, 80 }, { 90, 90 }, { -90, -90 },
        { 120, 120 }, { 180, 180 },
    };
    static const fsp_real up[3] = { 0, 1, 0 };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        fsp_real p[4][3];
        fsp_frame f;
        double t = cases[i].want * DEG;
        turned_face(p, cases[i].pitch * DEG, 0);
        assert_ok(fsp_frame_from_points_up(&f, (const fsp_real(*)[3])p, up), NULL);
        expect_vec(f.x, 1, 0, 0, 1e-15);
        expect_vec(f.y, 0, cos(t), sin(t), 1e-12);
        expect_vec(f.z, 0, -sin(t), cos(t), 1e-12);
        expect_orthonormal_right_handed(&f);
    }
}

static void frame_up_is_continuous_where_it_turns(void **state)
{
    /* either side of 45 and 75 degrees, 2e-7 degrees apart, y moves by about that much */
    static const double at[] = { 45, 75, -45, -75 };
    static const fsp_real up[3] = { 0, 1, 0 };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof at / sizeof at[0]; i++) {
        fsp_real p[4][3];
        fsp_frame a, b;
        turned_face(p, (at[i] - 1e-7) * DEG, 0);
        assert_ok(fsp_frame_from_points_up(&a, (const fsp_real(*)[3])p, up), NULL);
        turned_face(p, (at[i] + 1e-7) * DEG, 0);
        assert_ok(fsp_frame_from_points_up(&b, (const fsp_real(*)[3])p, up), NULL);
        expect_vec(a.y, b.y[0], b.y[1], b.y[2], 2e-8);
    }
}

static void frame_up_along_the_eye_line_or_none_gives_the_four_points_frame(void **state)
{
    /* a face rolled 90 degrees has its eye line along the up; an up of zero, NaN or infinity
     * says nothing either: the frame is fsp_frame_from_points' to the bit */
    static const fsp_real ups[][3] = { { 0, 1, 0 }, { 0, 0, 0 }, { 0, NAN, 0 }, { 0, INFINITY, 0 } };
    static const double roll[] = { 90, 0, 0, 0 };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof ups / sizeof ups[0]; i++) {
        fsp_real p[4][3];
        fsp_frame f, old;
        turned_face(p, 20 * DEG, roll[i] * DEG);
        test_poison(&f, sizeof f);
        assert_ok(fsp_frame_from_points_up(&f, (const fsp_real(*)[3])p, ups[i]), NULL);
        assert_ok(fsp_frame_from_points(&old, (const fsp_real(*)[3])p), NULL);
        assert_memory_equal(&f, &old, sizeof f);
    }
}

static void frame_up_rejects_what_the_four_points_frame_rejects(void **state)
{
    static const fsp_real re[3] = { -1, 1, 0 }, rm[3] = { -0.5, -1, 0 }, lm[3] = { 0.5, -1, 0 },
                          up[3] = { 0, 1, 0 };
    fsp_real p[4][3];
    fsp_frame f, ref;
    (void)state;
    test_poison(&f, sizeof f);
    test_poison(&ref, sizeof ref);
    frame_pts(p, re, re, rm, lm);
    assert_int_equal(fsp_frame_from_points_up(&f, (const fsp_real(*)[3])p, up), FSP_E_DEGENERATE);
    frame_pts(p, re, (const fsp_real[3]){ 1, 1, 0 }, (const fsp_real[3]){ -3, 1, 0 },
              (const fsp_real[3]){ 5, 1, 0 });
    assert_int_equal(fsp_frame_from_points_up(&f, (const fsp_real(*)[3])p, up), FSP_E_DEGENERATE);
    assert_memory_equal(&f, &ref, sizeof f); /* untouched */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(landmarks_feature_names_and_control_points_are_the_documented_ones),
        cmocka_unit_test(landmarks_read_gives_the_four_features),
        cmocka_unit_test(landmarks_read_accepts_any_order_comments_blank_lines_and_other_names),
        cmocka_unit_test(landmarks_read_gives_identical_results_for_crlf_and_lf),
        cmocka_unit_test(landmarks_read_never_reads_past_an_unterminated_buffer),
        cmocka_unit_test(landmarks_read_rejects_each_row_of_the_bad_input_table_with_its_code_and_line),
        cmocka_unit_test(landmarks_read_rejects_every_truncation_at_a_line_end),
        cmocka_unit_test(landmarks_write_then_read_gives_bit_identical_values),
        cmocka_unit_test(landmarks_write_reports_a_failing_sink_as_io),
        cmocka_unit_test(landmarks_check_accepts_a_face),
        cmocka_unit_test(landmarks_check_rejects_a_feature_not_strictly_inside_the_grid),
        cmocka_unit_test(landmarks_check_rejects_the_right_eye_not_left_of_the_left_eye),
        cmocka_unit_test(landmarks_check_rejects_swapped_mouth_corners),
        cmocka_unit_test(landmarks_check_rejects_the_right_mouth_corner_above_the_right_eye),
        cmocka_unit_test(landmarks_check_rejects_the_left_mouth_corner_above_the_left_eye),
        cmocka_unit_test(landmarks_check_rejects_an_eye_below_the_other_sides_mouth_corner),
        cmocka_unit_test(landmarks_check_rejects_a_right_feature_right_of_a_left_one),
        cmocka_unit_test(landmarks_check_rejects_two_points_closer_than_the_minimum_spacing),
        cmocka_unit_test(frame_of_a_front_facing_face_is_the_world_axes_with_the_eye_distance),
        cmocka_unit_test(frame_follows_a_rotated_scaled_and_moved_face),
        cmocka_unit_test(frame_orthogonalises_y_against_the_eye_line),
        cmocka_unit_test(frame_vector_to_world_undoes_vector_to_local_for_random_faces),
        cmocka_unit_test(frame_rejects_coinciding_eyes_and_a_mouth_on_the_eye_line),
        cmocka_unit_test(frame_up_is_the_grids_up_for_a_face_pitched_in_its_grid),
        cmocka_unit_test(frame_up_follows_the_eyes_of_a_rolled_face),
        cmocka_unit_test(frame_up_turns_to_the_four_points_y_beyond_its_angles),
        cmocka_unit_test(frame_up_is_continuous_where_it_turns),
        cmocka_unit_test(frame_up_along_the_eye_line_or_none_gives_the_four_points_frame),
        cmocka_unit_test(frame_up_rejects_what_the_four_points_frame_rejects),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
