/* tests/test_text.c — the shared line reader and writer (src/text.c, src/text_int.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "../src/text_int.h"

/* Every reader test works on a malloc'd copy of exactly the text's length, with no NUL
 * after it, so that AddressSanitizer catches a read past the end. */
static char *exact(const char *s, size_t len)
{
    char *p = malloc(len ? len : 1);
    assert_non_null(p);
    memcpy(p, s, len);
    return p;
}

static void next_word_is(fspi_text *t, const char *want)
{
    const char *w;
    size_t n;
    assert_true(fspi_text_word(t, &w, &n));
    assert_int_equal(n, strlen(want));
    assert_memory_equal(w, want, n);
}

static void text_next_line_skips_blank_and_comment_lines_and_counts_physical_lines(void **state)
{
    static const char s[] = "a\n\n# only a comment\n  \t \n  b c # d e\nf";
    char *buf = exact(s, sizeof s - 1);
    fspi_text t;
    (void)state;
    fspi_text_init(&t, buf, sizeof s - 1);
    assert_true(fspi_text_next_line(&t));
    assert_int_equal(t.line, 1);
    next_word_is(&t, "a");
    assert_true(fspi_text_line_done(&t));
    assert_true(fspi_text_next_line(&t));
    assert_int_equal(t.line, 5); /* lines 2, 3 and 4 hold nothing */
    next_word_is(&t, "b");
    next_word_is(&t, "c");
    assert_true(fspi_text_line_done(&t)); /* "# d e" is a comment */
    assert_true(fspi_text_next_line(&t));
    assert_int_equal(t.line, 6);
    next_word_is(&t, "f"); /* the last line has no LF and the buffer no NUL */
    assert_false(fspi_text_next_line(&t));
    assert_false(fspi_text_next_line(&t));
    free(buf);
}

static void text_next_line_treats_crlf_like_lf(void **state)
{
    static const char s[] = "one two\r\n\r\n# c\r\nthree\r\n";
    char *buf = exact(s, sizeof s - 1);
    fspi_text t;
    const char *w;
    size_t n;
    (void)state;
    fspi_text_init(&t, buf, sizeof s - 1);
    assert_true(fspi_text_next_line(&t));
    next_word_is(&t, "one");
    next_word_is(&t, "two"); /* not "two\r" */
    assert_false(fspi_text_word(&t, &w, &n));
    assert_true(fspi_text_next_line(&t));
    assert_int_equal(t.line, 4);
    next_word_is(&t, "three");
    assert_true(fspi_text_line_done(&t));
    assert_false(fspi_text_next_line(&t));
    free(buf);
}

/* A buffer of no bytes is never read, which aarch64's gcc 12 cannot see (it warns that
 * its bytes are uninitialised, with -Werror an error in make check-cross). */
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
static void text_next_line_returns_nothing_for_empty_input(void **state)
{
    fspi_text t;
    char *buf = exact("", 0);
    (void)state;
    fspi_text_init(&t, buf, 0);
    assert_false(fspi_text_next_line(&t));
    assert_int_equal(t.line, 0);
    free(buf);
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

static void text_accept_consumes_only_an_exact_match(void **state)
{
    static const char s[] = "sizes size 3";
    fspi_text t;
    (void)state;
    fspi_text_init(&t, s, sizeof s - 1);
    assert_true(fspi_text_next_line(&t));
    assert_false(fspi_text_accept(&t, "size")); /* "sizes" is not "size" */
    assert_false(fspi_text_accept(&t, "sizes2"));
    assert_true(fspi_text_accept(&t, "sizes"));
    assert_true(fspi_text_accept(&t, "size"));
    next_word_is(&t, "3");
}

static fsp_result header_of(const char *s, fsp_diag *d)
{
    fspi_text t;
    size_t len = strlen(s);
    char *buf = exact(s, len);
    fsp_result r;
    fspi_text_init(&t, buf, len);
    r = fspi_text_header(&t, "facespline-grid", 1, d);
    free(buf);
    return r;
}

static void text_header_accepts_the_magic_and_version_with_a_comment_and_crlf(void **state)
{
    fsp_diag d;
    (void)state;
    assert_ok(header_of("facespline-grid 1", &d), &d);
    assert_ok(header_of("facespline-grid 1\r\nsize 1 1\r\n", &d), &d);
    assert_ok(header_of("facespline-grid 1   # written by hand\n", &d), &d);
}

static void expect_header(const char *s, fsp_result want, int line, int column, const char *field)
{
    fsp_diag d;
    memset(&d, 0x5a, sizeof d);
    assert_result(header_of(s, &d), want, &d);
    assert_int_equal(d.line, line);
    if (column >= 0)
        assert_int_equal(d.column, column);
    assert_string_equal(d.field, field);
}

static void text_header_rejects_each_bad_first_line_with_its_code(void **state)
{
    (void)state;
    expect_header("", FSP_E_TRUNCATED, 1, -1, "magic");
    expect_header("facespline-mask 1\n", FSP_E_MAGIC, 1, -1, "magic");
    expect_header("facespline-grid1\n", FSP_E_MAGIC, 1, -1, "magic");
    expect_header("\nfacespline-grid 1\n", FSP_E_MAGIC, 1, -1, "magic"); /* the first line */
    expect_header("# comment\nfacespline-grid 1\n", FSP_E_MAGIC, 1, -1, "magic");
    /* the column of the version word: "facespline-grid " is 16 characters */
    expect_header("facespline-grid 2\n", FSP_E_VERSION, 1, 17, "version");
    expect_header("facespline-grid 0\n", FSP_E_VERSION, 1, 17, "version");
    expect_header("facespline-grid -1\n", FSP_E_VERSION, 1, 17, "version");
    expect_header("facespline-grid 99999999999999999999\n", FSP_E_VERSION, 1, 17, "version");
    expect_header("facespline-grid 1.0\n", FSP_E_SYNTAX, 1, 17, "version");
    expect_header("facespline-grid\n", FSP_E_SYNTAX, 1, -1, "version");
    /* trailing garbage at its own first character: "facespline-grid 1 " is 18 characters */
    expect_header("facespline-grid 1 extra\n", FSP_E_SYNTAX, 1, 19, "version");
}

static fsp_result real_of(const char *s, fsp_real *v, fsp_diag *d)
{
    fspi_text t;
    size_t len = strlen(s);
    char *buf = exact(s, len);
    fsp_result r;
    fspi_text_init(&t, buf, len);
    assert_true(fspi_text_next_line(&t));
    next_word_is(&t, "v");
    r = fspi_text_real(&t, v, "val", d);
    free(buf);
    return r;
}

static void text_real_reads_decimal_numbers_exactly_as_strtod(void **state)
{
    fsp_real v;
    fsp_diag d;
    (void)state;
    assert_ok(real_of("v 0.25", &v, &d), &d);
    assert_true(v == 0.25);
    assert_ok(real_of("v -1.5e3\r\n", &v, &d), &d);
    assert_true(v == -1500.0);
    assert_ok(real_of("v -0", &v, &d), &d);
    assert_true(v == 0.0 && signbit(v));
    assert_ok(real_of("v 0.1", &v, &d), &d);
    assert_true(v == 0.1);
    assert_ok(real_of("v 1e-320", &v, &d), &d); /* a denormal is finite */
    assert_true(v > 0.0 && v < 1e-300);
}

static void expect_real(const char *s, fsp_result want, int column)
{
    fsp_real v = TEST_POISON;
    fsp_diag d;
    memset(&d, 0x5a, sizeof d);
    assert_result(real_of(s, &v, &d), want, &d);
    assert_true(v == TEST_POISON);
    assert_int_equal(d.line, 1);
    assert_int_equal(d.column, column);
    assert_string_equal(d.field, "val");
}

static void text_real_rejects_non_numbers_and_non_finite_values_at_their_column(void **state)
{
    (void)state;
    expect_real("v   nan", FSP_E_NOT_FINITE, 5);
    expect_real("v NaN", FSP_E_NOT_FINITE, 3);
    expect_real("v inf", FSP_E_NOT_FINITE, 3);
    expect_real("v -Infinity", FSP_E_NOT_FINITE, 3);
    expect_real("v 1e999", FSP_E_NOT_FINITE, 3);
    expect_real("v -1e400", FSP_E_NOT_FINITE, 3);
    expect_real("v 1.5x", FSP_E_SYNTAX, 3);
    expect_real("v 1e", FSP_E_SYNTAX, 3);
    expect_real("v x", FSP_E_SYNTAX, 3);
    expect_real("v 1111111111111111111111111111111111111111111111111111111111111111111111",
                FSP_E_SYNTAX, 3);
    expect_real("v", FSP_E_SYNTAX, 2); /* the line ends */
}

static void text_real_never_reads_past_a_number_at_the_end_of_the_buffer(void **state)
{
    /* "v 12" followed in memory by "345": strtod on the raw buffer would read 12345. */
    static const char s[] = "v 12345";
    char *buf = exact(s, 4);
    fspi_text t;
    fsp_real v;
    fsp_diag d;
    (void)state;
    fspi_text_init(&t, buf, 4);
    assert_true(fspi_text_next_line(&t));
    next_word_is(&t, "v");
    assert_ok(fspi_text_real(&t, &v, "val", &d), &d);
    assert_true(v == 12.0);
    free(buf);
}

static fsp_result int_of(const char *s, long lo, long hi, int count, int *v, fsp_diag *d)
{
    fspi_text t;
    size_t len = strlen(s);
    char *buf = exact(s, len);
    fsp_result r;
    fspi_text_init(&t, buf, len);
    assert_true(fspi_text_next_line(&t));
    r = count ? fspi_text_count(&t, lo, hi, v, "n", d) : fspi_text_int(&t, lo, hi, v, "n", d);
    free(buf);
    return r;
}

static void text_int_reads_integers_within_the_bounds(void **state)
{
    int v = -99;
    fsp_diag d;
    (void)state;
    assert_ok(int_of("12", 1, 12, 0, &v, &d), &d);
    assert_int_equal(v, 12);
    assert_ok(int_of("-3", -3, 0, 0, &v, &d), &d);
    assert_int_equal(v, -3);
    assert_ok(int_of("007", 0, 10, 0, &v, &d), &d);
    assert_int_equal(v, 7);
}

static void expect_int(const char *s, long lo, long hi, int count, fsp_result want)
{
    int v = -99;
    fsp_diag d;
    memset(&d, 0x5a, sizeof d);
    assert_result(int_of(s, lo, hi, count, &v, &d), want, &d);
    assert_int_equal(v, -99);
    assert_int_equal(d.line, 1);
    assert_int_equal(d.column, 1);
    assert_string_equal(d.field, "n");
}

static void text_int_rejects_out_of_range_overflowing_and_non_integer_words(void **state)
{
    (void)state;
    expect_int("13", 0, 12, 0, FSP_E_RANGE);
    expect_int("-1", 0, 12, 0, FSP_E_RANGE);
    expect_int("99999999999999999999", 0, 12, 0, FSP_E_RANGE);       /* overflows a long */
    expect_int("-99999999999999999999", 0, 12, 0, FSP_E_RANGE);
    expect_int("1234567890123456789012345678901234567890", 0, 12, 0, FSP_E_RANGE);
    expect_int("abcdefghijabcdefghijabcdefghijabcdefghij", 0, 12, 0, FSP_E_SYNTAX);
    expect_int("1.0", 0, 12, 0, FSP_E_SYNTAX);
    expect_int("3x", 0, 12, 0, FSP_E_SYNTAX);
    expect_int("0x10", 0, 100, 0, FSP_E_SYNTAX);
}

static void text_count_reports_above_the_maximum_as_too_large_and_below_as_range(void **state)
{
    (void)state;
    expect_int("513", 1, 512, 1, FSP_E_TOO_LARGE);
    expect_int("100000", 1, 512, 1, FSP_E_TOO_LARGE);
    expect_int("99999999999999999999", 1, 512, 1, FSP_E_TOO_LARGE);
    expect_int("1234567890123456789012345678901234567890", 1, 512, 1, FSP_E_TOO_LARGE);
    expect_int("0", 1, 512, 1, FSP_E_RANGE);
    expect_int("2", 3, 128, 1, FSP_E_RANGE);
    expect_int("-5", 1, 512, 1, FSP_E_RANGE);
    expect_int("-99999999999999999999", 1, 512, 1, FSP_E_RANGE);
    expect_int("five", 1, 512, 1, FSP_E_SYNTAX);
}

static void text_name_copies_a_word_and_rejects_long_names_and_nul_bytes(void **state)
{
    static const char s[] = "abc 0123456789 x\0y";
    char *buf = exact(s, sizeof s - 1);
    char out[11];
    fspi_text t;
    fsp_diag d;
    (void)state;
    fspi_text_init(&t, buf, sizeof s - 1);
    assert_true(fspi_text_next_line(&t));
    assert_ok(fspi_text_name(&t, out, sizeof out, "name", &d), &d);
    assert_string_equal(out, "abc");
    assert_ok(fspi_text_name(&t, out, sizeof out, "name", &d), &d); /* 10 characters fit */
    assert_string_equal(out, "0123456789");
    assert_result(fspi_text_name(&t, out, sizeof out, "name", &d), FSP_E_SYNTAX, &d);
    assert_int_equal(d.column, 16);
    assert_string_equal(out, "0123456789"); /* untouched */
    free(buf);

    fspi_text_init(&t, "01234567890", 11);
    assert_true(fspi_text_next_line(&t));
    assert_result(fspi_text_name(&t, out, sizeof out, "name", &d), FSP_E_TOO_LARGE, &d);
    fspi_text_init(&t, "", 0);
    fspi_text_next_line(&t);
    assert_result(fspi_text_name(&t, out, sizeof out, "name", &d), FSP_E_SYNTAX, &d);
}

static void text_line_end_rejects_a_word_left_on_the_line(void **state)
{
    static const char s[] = "a b  c\nd   # comment";
    fspi_text t;
    fsp_diag d;
    (void)state;
    fspi_text_init(&t, s, sizeof s - 1);
    assert_true(fspi_text_next_line(&t));
    next_word_is(&t, "a");
    next_word_is(&t, "b");
    assert_result(fspi_text_line_end(&t, "entry", &d), FSP_E_SYNTAX, &d);
    assert_int_equal(d.line, 1);
    assert_string_equal(d.field, "entry");
    assert_non_null(strstr(d.message, "'c'"));
    assert_true(fspi_text_next_line(&t));
    next_word_is(&t, "d");
    assert_ok(fspi_text_line_end(&t, "entry", &d), &d);
    assert_ok(fspi_text_line_end(&t, "entry", NULL), NULL); /* diag may be NULL */
    assert_int_equal(fspi_text_fail(&t, NULL, FSP_E_RANGE, "x", "no diag"), FSP_E_RANGE);
}

static void format_real_is_the_shortest_of_15_and_17_digits_that_reads_back(void **state)
{
    char s[40];
    (void)state;
    fspi_format_real(s, sizeof s, 0.1);
    assert_string_equal(s, "0.1");
    fspi_format_real(s, sizeof s, 1.0 / 3.0); /* needs 17 digits: 0.333333333333333 != 1/3 */
    assert_string_equal(s, "0.33333333333333331");
    fspi_format_real(s, sizeof s, -0.0);
    assert_string_equal(s, "-0");
    fspi_format_real(s, sizeof s, 1e300);
    assert_string_equal(s, "1e+300");
    fspi_format_real(s, sizeof s, 2.5);
    assert_string_equal(s, "2.5");
}

static void format_real_round_trips_random_doubles_bit_for_bit(void **state)
{
    test_rng rng = { 42 };
    int i;
    (void)state;
    for (i = 0; i < 20000; i++) {
        double v = test_rng_uniform(&rng, -1.0, 1.0) * pow(10.0, test_rng_uniform(&rng, -300, 300));
        double back;
        char s[40];
        fspi_format_real(s, sizeof s, v);
        back = strtod(s, NULL);
        assert_memory_equal(&back, &v, sizeof v);
    }
}

typedef struct failing_sink { tool_membuf b; size_t limit; int calls; } failing_sink;

static int fail_after(void *user, const char *data, size_t len)
{
    failing_sink *f = user;
    f->calls++;
    if (f->b.len + len > f->limit)
        return 1;
    return tool_membuf_sink(&f->b, data, len);
}

static void out_writer_keeps_the_order_over_many_flushes(void **state)
{
    fspi_out o;
    tool_membuf b = { 0 };
    char want[64];
    const char *p;
    int i;
    (void)state;
    fspi_out_init(&o, tool_membuf_sink, &b);
    for (i = 0; i < 3000; i++) {
        fspi_out_printf(&o, "line %d", i);
        fspi_out_real(&o, i * 0.5);
        fspi_out_printf(&o, "\n");
    }
    assert_ok(fspi_out_finish(&o), NULL);
    assert_true(b.len > 2 * sizeof o.buf); /* it did flush more than once */
    p = b.data;
    for (i = 0; i < 3000; i++) {
        char num[40];
        fspi_format_real(num, sizeof num, i * 0.5);
        snprintf(want, sizeof want, "line %d %s\n", i, num);
        assert_memory_equal(p, want, strlen(want));
        p += strlen(want);
    }
    assert_true(p == b.data + b.len);
    tool_membuf_free(&b);
}

static void out_writer_reports_a_failing_sink_as_io_and_stops_calling_it(void **state)
{
    fspi_out o;
    failing_sink f = { { 0 }, 5000, 0 };
    int i, calls;
    (void)state;
    fspi_out_init(&o, fail_after, &f);
    for (i = 0; i < 3000; i++)
        fspi_out_printf(&o, "some text %d\n", i);
    calls = f.calls;
    for (i = 0; i < 3000; i++)
        fspi_out_printf(&o, "more text %d\n", i);
    assert_int_equal(fspi_out_finish(&o), FSP_E_IO);
    assert_int_equal(f.calls, calls); /* sticky: no calls after the failure */
    tool_membuf_free(&f.b);
}

/* The index of a failure: -1 from the fail functions, the caller's number after
 * fspi_diag_index, and untouched when the result is FSP_OK. */
static void diag_index_is_minus_one_unless_the_caller_names_an_item(void **state)
{
    fsp_diag d;
    (void)state;
    memset(&d, 0x5a, sizeof d);
    assert_int_equal(fspi_diag_fail(&d, FSP_E_RANGE, 3, "x", "bad"), FSP_E_RANGE);
    assert_int_equal(d.index, -1);
    assert_int_equal(fspi_diag_index(&d, 17, fspi_diag_fail(&d, FSP_E_RANGE, 3, "x", "bad")),
                     FSP_E_RANGE);
    assert_int_equal(d.index, 17);
    assert_int_equal(fspi_diag_index(&d, 5, FSP_OK), FSP_OK);
    assert_int_equal(d.index, 17);
    assert_int_equal(fspi_diag_index(NULL, 5, FSP_E_SYNTAX), FSP_E_SYNTAX);
}

/* The one result table: every code has its own name and a text; FSP_E_NOMEM is in it. */
static void result_table_names_every_code_once_including_nomem(void **state)
{
    int i, j;
    (void)state;
    assert_string_equal(fsp_result_name(FSP_E_NOMEM), "FSP_E_NOMEM");
    assert_string_equal(fsp_result_string(FSP_E_NOMEM), "out of memory");
    for (i = 0; i < FSP_RESULT_COUNT; i++) {
        assert_int_equal(strncmp(fsp_result_name((fsp_result)i), "FSP_", 4), 0);
        assert_true(fsp_result_string((fsp_result)i)[0] != '\0');
        for (j = 0; j < i; j++)
            assert_string_not_equal(fsp_result_name((fsp_result)i), fsp_result_name((fsp_result)j));
    }
}

/* fsp_result_name gives the enumerator as spelt in diag.h, for every code of the table. */
static void result_names_are_the_enumerators(void **state)
{
    (void)state;
    assert_string_equal(fsp_result_name(FSP_OK), "FSP_OK");
    assert_string_equal(fsp_result_name(FSP_E_SYNTAX), "FSP_E_SYNTAX");
    assert_string_equal(fsp_result_name(FSP_E_RANGE), "FSP_E_RANGE");
    assert_string_equal(fsp_result_name(FSP_E_IO), "FSP_E_IO");
    assert_non_null(fsp_result_name((fsp_result)9999));
    assert_string_equal(fsp_result_string((fsp_result)9999), "unknown result");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(text_next_line_skips_blank_and_comment_lines_and_counts_physical_lines),
        cmocka_unit_test(diag_index_is_minus_one_unless_the_caller_names_an_item),
        cmocka_unit_test(result_table_names_every_code_once_including_nomem),
        cmocka_unit_test(result_names_are_the_enumerators),
        cmocka_unit_test(text_next_line_treats_crlf_like_lf),
        cmocka_unit_test(text_next_line_returns_nothing_for_empty_input),
        cmocka_unit_test(text_accept_consumes_only_an_exact_match),
        cmocka_unit_test(text_header_accepts_the_magic_and_version_with_a_comment_and_crlf),
        cmocka_unit_test(text_header_rejects_each_bad_first_line_with_its_code),
        cmocka_unit_test(text_real_reads_decimal_numbers_exactly_as_strtod),
        cmocka_unit_test(text_real_rejects_non_numbers_and_non_finite_values_at_their_column),
        cmocka_unit_test(text_real_never_reads_past_a_number_at_the_end_of_the_buffer),
        cmocka_unit_test(text_int_reads_integers_within_the_bounds),
        cmocka_unit_test(text_int_rejects_out_of_range_overflowing_and_non_integer_words),
        cmocka_unit_test(text_count_reports_above_the_maximum_as_too_large_and_below_as_range),
        cmocka_unit_test(text_name_copies_a_word_and_rejects_long_names_and_nul_bytes),
        cmocka_unit_test(text_line_end_rejects_a_word_left_on_the_line),
        cmocka_unit_test(format_real_is_the_shortest_of_15_and_17_digits_that_reads_back),
        cmocka_unit_test(format_real_round_trips_random_doubles_bit_for_bit),
        cmocka_unit_test(out_writer_keeps_the_order_over_many_flushes),
        cmocka_unit_test(out_writer_reports_a_failing_sink_as_io_and_stops_calling_it),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
