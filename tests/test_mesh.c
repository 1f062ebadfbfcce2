/* tests/test_mesh.c — the OBJ reader and its bad-input table. */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

static const char cube[] =
    "# a cube\n"
    "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n"
    "f 1 5 8 4\nf 2 3 7 6\nf 1 2 6 5\nf 4 8 7 3\nf 1 4 3 2\nf 5 6 7 8\n";

static void obj_reads_the_cube_with_zero_based_indices(void **state)
{
    fsp_obj_counts c, cap = { 8, 6, 24 }, got;
    fsp_real v[24];
    int fs[7], fv[24], fl[6];
    fsp_diag d;
    (void)state;
    assert_ok(fsp_obj_count(&c, cube, strlen(cube), &d), &d);
    assert_int_equal(c.vertices, 8);
    assert_int_equal(c.faces, 6);
    assert_int_equal(c.indices, 24);
    test_poison_reals(v, 24);
    assert_ok(fsp_obj_read(v, fs, fv, fl, &got, &cap, cube, strlen(cube), &d), &d);
    assert_near(v[0], -1, 0);
    assert_near(v[23], 1, 0);
    assert_int_equal(fs[0], 0);
    assert_int_equal(fs[6], 24);
    assert_int_equal(fv[0], 0);
    assert_int_equal(fv[1], 4); /* "f 1 5 8 4" */
    assert_int_equal(fv[23], 7);
    assert_int_equal(fl[0], 10); /* the first face is on line 10 */
    assert_int_equal(fl[5], 15);
}

static void obj_accepts_slashes_negatives_w_colours_and_crlf(void **state)
{
    static const char txt[] = "o t\r\nv 0 0 0 1\r\nv 1 0 0 0.5 0.5 0.5\r\nv 0 1 0\r\n"
                              "vt 0 0\r\nvn 0 0 1\r\ns off\r\nf 1/1/1 3//1 2/1\r\nf -3 -2 -1\r\n";
    fsp_obj_counts c, got;
    fsp_real v[9];
    int fs[3], fv[6];
    fsp_diag d;
    (void)state;
    assert_ok(fsp_obj_count(&c, txt, strlen(txt), &d), &d);
    assert_ok(fsp_obj_read(v, fs, fv, NULL, &got, &c, txt, strlen(txt), &d), &d);
    assert_int_equal(got.faces, 2);
    assert_int_equal(fv[0], 0);
    assert_int_equal(fv[1], 2);
    assert_int_equal(fv[2], 1);
    assert_int_equal(fv[3], 0); /* -3 of three vertices */
    assert_int_equal(fv[5], 2);
}

/* The bad-input table: each case gives its code and its line. */
static void obj_bad_inputs_give_their_code_and_line(void **state)
{
    static const struct {
        const char *txt;
        fsp_result want;
        int line;
    } bad[] = {
        { "", FSP_E_MISSING, 0 },
        { "# only a comment\n", FSP_E_MISSING, 1 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\n", FSP_E_MISSING, 3 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", FSP_E_RANGE, 4 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", FSP_E_RANGE, 4 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", FSP_E_RANGE, 4 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n", FSP_E_RANGE, 4 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n", FSP_E_RANGE, 4 },
        { "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", FSP_E_NOT_FINITE, 1 },
        { "v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n", FSP_E_NOT_FINITE, 2 },
        { "v 0 0 0\nv 1e999 0 0\nv 0 1 0\nf 1 2 3\n", FSP_E_NOT_FINITE, 2 },
        { "v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", FSP_E_SYNTAX, 1 },
        { "v 0 0 0 1 2\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", FSP_E_SYNTAX, 1 },
        { "v 0 0 0 junk\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", FSP_E_SYNTAX, 1 },
        { "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3 x\r\n", FSP_E_SYNTAX, 4 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nbogus 1 2\n", FSP_E_SYNTAX, 5 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3/x\n", FSP_E_SYNTAX, 4 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 /3\n", FSP_E_SYNTAX, 4 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n\001\002\n", FSP_E_SYNTAX, 5 },
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        fsp_obj_counts c = { -5, -5, -5 };
        fsp_diag d;
        fsp_result r;
        memset(&d, 0, sizeof d);
        r = fsp_obj_count(&c, bad[i].txt, strlen(bad[i].txt), &d);
        if (r != bad[i].want || d.line != bad[i].line)
            fail_msg("case %zu: got %s at line %d, want %s at line %d (%s)", i,
                     fsp_result_name(r), d.line, fsp_result_name(bad[i].want), bad[i].line,
                     d.message);
        assert_int_equal(c.vertices, -5); /* untouched */
    }
}

/* Every truncation of a good file is either read or refused, never past its end (the
 * buffer is exactly the prefix: ASan catches a read beyond it). */
static void obj_truncated_at_every_byte_is_safe(void **state)
{
    size_t n, len = strlen(cube);
    int ok = 0;
    (void)state;
    for (n = 0; n < len; n++) {
        char *b = test_malloc(n ? n : 1);
        fsp_obj_counts c;
        fsp_diag d;
        fsp_result r;
        memcpy(b, cube, n);
        r = fsp_obj_count(&c, b, n, &d);
        if (r == FSP_OK)
            ok++;
        else
            assert_true(d.line >= 0);
        test_free(b);
    }
    assert_true(ok > 0); /* cut after a complete face line it still reads */
}

static void obj_truncated_at_every_line_reports_that_line_or_reads(void **state)
{
    size_t len = strlen(cube), n;
    int lines = 0;
    (void)state;
    for (n = 0; n <= len; n++) {
        fsp_obj_counts c;
        fsp_diag d;
        fsp_result r;
        if (n < len && cube[n] != '\n')
            continue;
        lines++;
        memset(&d, 0, sizeof d);
        r = fsp_obj_count(&c, cube, n, &d);
        if (lines <= 9) /* up to the last v line: no face yet */
            assert_result(r, FSP_E_MISSING, &d);
        else
            assert_ok(r, &d);
    }
    assert_int_equal(lines, 16);
}

static void obj_read_refuses_small_arrays(void **state)
{
    fsp_obj_counts cap = { 8, 5, 24 }, got = { -1, -1, -1 };
    fsp_real v[24];
    int fs[7], fv[24];
    fsp_diag d;
    (void)state;
    assert_result(fsp_obj_read(v, fs, fv, NULL, &got, &cap, cube, strlen(cube), &d),
                  FSP_E_BUFFER, &d);
    assert_int_equal(got.faces, -1);
}

/* One vertex more than FSP_OBJ_MAX_VERTICES is refused at the line that exceeds it. */
static void obj_huge_vertex_count_is_too_large(void **state)
{
    const size_t n = (size_t)FSP_OBJ_MAX_VERTICES + 1, len = 8 * n;
    char *b;
    size_t i;
    fsp_obj_counts c;
    fsp_diag d;
    (void)state;
    if (getenv("FSP_SANITIZED"))
        skip(); /* 4 million lines: the normal pass covers it */
    b = malloc(len);
    assert_non_null(b);
    for (i = 0; i < n; i++)
        memcpy(b + 8 * i, "v 0 0 0\n", 8);
    assert_result(fsp_obj_count(&c, b, len, &d), FSP_E_TOO_LARGE, &d);
    assert_int_equal(d.line, FSP_OBJ_MAX_VERTICES + 1);
    free(b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(obj_reads_the_cube_with_zero_based_indices),
        cmocka_unit_test(obj_accepts_slashes_negatives_w_colours_and_crlf),
        cmocka_unit_test(obj_bad_inputs_give_their_code_and_line),
        cmocka_unit_test(obj_truncated_at_every_byte_is_safe),
        cmocka_unit_test(obj_truncated_at_every_line_reports_that_line_or_reads),
        cmocka_unit_test(obj_read_refuses_small_arrays),
        cmocka_unit_test(obj_huge_vertex_count_is_too_large),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
