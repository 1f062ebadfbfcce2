/* tests/test_anim.c — keyframe sequences: format, sampling at keys and between them. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "testutil.h"

static fsp_au_table table;

static int setup(void **state)
{
    static const char text[] = "facespline-au 1\n"
                               "au 1 inner\ncp 4 7 0 0.1 0\n"
                               "au 12L smile\ncp 8 9 0.1 0.1 0\n"
                               "au 12R smile\ncp 8 6 -0.1 0.1 0\n"
                               "au 26 jaw\ncp 11 7 0 -0.3 0\n"
                               "expr neutral\n"
                               "expr happy\nuse 12 1\nuse 1 0.5\n";
    (void)state;
    return fsp_au_table_read(&table, text, sizeof text - 1, NULL) == FSP_OK ? 0 : -1;
}

static int ix(const char *id)
{
    int i = fsp_au_find(&table, id);
    assert_true(i >= 0);
    return i;
}

static void read_ok(fsp_seq *s, const char *text)
{
    fsp_diag d;
    assert_ok(fsp_seq_read(s, text, strlen(text), &table, &d), &d);
}

static void keys_are_exact_at_their_frames(void **state)
{
    static fsp_seq s;
    fsp_au_weights w;
    (void)state;
    read_ok(&s, "facespline-seq 1\nfps 10\nkey 0 neutral\nkey 0.5 au 12L=0.3,26=0.7 smooth\n"
                "key 1.2 happy\nkey 2 au 1=0.1\n");
    assert_int_equal(s.nkeys, 4);
    assert_int_equal(fsp_seq_frame_count(&s), 21);
    fsp_seq_sample(&w, &s, 0);
    assert_near(w.w[ix("12L")], 0, 0);
    fsp_seq_sample(&w, &s, 5);
    assert_near(w.w[ix("12L")], 0.3, 0);
    assert_near(w.w[ix("26")], 0.7, 0);
    assert_near(w.w[ix("12R")], 0, 0);
    fsp_seq_sample(&w, &s, 12);
    assert_near(w.w[ix("12L")], 1, 0);
    assert_near(w.w[ix("12R")], 1, 0);
    assert_near(w.w[ix("1")], 0.5, 0);
    fsp_seq_sample(&w, &s, 20);
    assert_near(w.w[ix("1")], 0.1, 0);
    assert_near(w.w[ix("12L")], 0, 0);
    /* beyond the ends the end keys hold */
    fsp_seq_sample(&w, &s, 50);
    assert_near(w.w[ix("1")], 0.1, 0);
    fsp_seq_sample(&w, &s, -3);
    assert_near(w.w[ix("26")], 0, 0);
}

static void linear_midpoint_is_the_mean_of_the_keys(void **state)
{
    static fsp_seq s;
    fsp_au_weights w;
    (void)state;
    read_ok(&s, "facespline-seq 1\nfps 4\nkey 0 au 26=0.2 linear\nkey 1 au 26=0.7,1=-1\n");
    fsp_seq_sample(&w, &s, 2);
    assert_near(w.w[ix("26")], (0.2 + 0.7) / 2, 0);
    assert_near(w.w[ix("1")], -0.5, 0);
    fsp_seq_sample(&w, &s, 1);
    assert_near(w.w[ix("26")], 0.2 + 0.25 * 0.5, 1e-15);
}

static void smooth_has_zero_slope_at_the_keys(void **state)
{
    static fsp_seq s;
    fsp_au_weights a, b;
    const double h = 1e-6;
    (void)state;
    read_ok(&s, "facespline-seq 1\nfps 24\nkey 1 au 26=0 smooth\nkey 3 au 26=1 smooth\n"
                "key 4 au 26=0\n");
    /* one-sided slopes next to each key are O(h), against 0.5 per second for linear */
    fsp_seq_sample_time(&a, &s, 1.0);
    fsp_seq_sample_time(&b, &s, 1.0 + h);
    assert_true(fabs((b.w[ix("26")] - a.w[ix("26")]) / h) < 1e-5);
    fsp_seq_sample_time(&a, &s, 3.0 - h);
    fsp_seq_sample_time(&b, &s, 3.0);
    assert_true(fabs((b.w[ix("26")] - a.w[ix("26")]) / h) < 1e-5);
    fsp_seq_sample_time(&a, &s, 3.0);
    fsp_seq_sample_time(&b, &s, 3.0 + h);
    assert_true(fabs((b.w[ix("26")] - a.w[ix("26")]) / h) < 1e-5);
    /* smoothstep at a quarter: 3/16 - 2/64 = 0.15625 */
    fsp_seq_sample_time(&a, &s, 1.5);
    assert_near(a.w[ix("26")], 0.15625, 1e-15);
    /* and the midpoint of a symmetric ease is still the mean */
    fsp_seq_sample_time(&a, &s, 2.0);
    assert_near(a.w[ix("26")], 0.5, 0);
}

static void hold_steps_at_the_next_key(void **state)
{
    static fsp_seq s;
    fsp_au_weights w;
    int f;
    (void)state;
    read_ok(&s, "facespline-seq 1\nfps 10\nkey 0 au 12L=0.25 hold\nkey 1 au 12L=1 hold\n"
                "key 2 au 12L=0\n");
    for (f = 0; f < 10; f++) {
        fsp_seq_sample(&w, &s, f);
        assert_near(w.w[ix("12L")], 0.25, 0);
    }
    for (f = 10; f < 20; f++) {
        fsp_seq_sample(&w, &s, f);
        assert_near(w.w[ix("12L")], 1, 0);
    }
    fsp_seq_sample(&w, &s, 20);
    assert_near(w.w[ix("12L")], 0, 0);
    fsp_seq_sample_time(&w, &s, 0.9999999);
    assert_near(w.w[ix("12L")], 0.25, 0);
}

static void au_lists_may_span_several_words(void **state)
{
    static fsp_seq a, b;
    (void)state;
    read_ok(&a, "facespline-seq 1\nfps 30\nkey 0 au 12L=0.5,26=0.25,1=1 hold\n");
    read_ok(&b, "facespline-seq 1\nfps 30\nkey 0 au 12L=0.5, 26=0.25 1=1 hold\n");
    assert_memory_equal(&a.key[0], &b.key[0], sizeof a.key[0]);
    assert_int_equal(b.key[0].ease, FSP_EASE_HOLD);
    assert_near(b.key[0].weights.w[ix("26")], 0.25, 0);
}

static void crlf_reads_like_lf(void **state)
{
    static fsp_seq a, b;
    (void)state;
    read_ok(&a, "facespline-seq 1\nfps 30\nkey 0 happy smooth\nkey 1 au 26=1\n");
    read_ok(&b, "facespline-seq 1\r\n# c\r\nfps 30\r\nkey 0 happy smooth # x\r\nkey 1 au 26=1\r\n");
    assert_int_equal(a.nkeys, b.nkeys);
    assert_int_equal(a.fps, b.fps);
    assert_memory_equal(a.key, b.key, sizeof a.key[0] * 2);
}

static void bad_sequences_give_their_code_and_line(void **state)
{
    static const struct {
        const char *text;
        fsp_result code;
        int line;
    } cases[] = {
        { "", FSP_E_TRUNCATED, 1 },
        { "facespline-au 1\n", FSP_E_MAGIC, 1 },
        { "facespline-seq 7\n", FSP_E_VERSION, 1 },
        { "facespline-seq 1\n", FSP_E_MISSING, 1 },
        { "facespline-seq 1\nfps 24\n", FSP_E_MISSING, 2 },
        { "facespline-seq 1\nkey 0 happy\n", FSP_E_MISSING, 2 },
        { "facespline-seq 1\nfps 0\n", FSP_E_RANGE, 2 },
        { "facespline-seq 1\nfps 99999999999\n", FSP_E_RANGE, 2 },
        { "facespline-seq 1\nfps 24\nfps 25\n", FSP_E_DUPLICATE, 3 },
        { "facespline-seq 1\nfps 24 x\n", FSP_E_SYNTAX, 2 },
        { "facespline-seq 1\nfps 24\nkey nan happy\n", FSP_E_NOT_FINITE, 3 },
        { "facespline-seq 1\nfps 24\nkey -1 happy\n", FSP_E_RANGE, 3 },
        { "facespline-seq 1\nfps 24\nkey 1e300 happy\n", FSP_E_RANGE, 3 },
        { "facespline-seq 1\nfps 24\nkey 1 happy\nkey 0.5 happy\n", FSP_E_ORDER, 4 },
        { "facespline-seq 1\nfps 24\nkey 1 happy\nkey 1 neutral\n", FSP_E_ORDER, 4 },
        { "facespline-seq 1\nfps 24\nkey 0 grumpy\n", FSP_E_UNKNOWN_NAME, 3 },
        { "facespline-seq 1\nfps 24\nkey 0 au 99=1\n", FSP_E_UNKNOWN_NAME, 3 },
        { "facespline-seq 1\nfps 24\nkey 0 au 26=x\n", FSP_E_SYNTAX, 3 },
        { "facespline-seq 1\nfps 24\nkey 0 au 26=inf\n", FSP_E_NOT_FINITE, 3 },
        { "facespline-seq 1\nfps 24\nkey 0 au\n", FSP_E_SYNTAX, 3 },
        { "facespline-seq 1\nfps 24\nkey 0 au 26=1,\n", FSP_E_SYNTAX, 3 },
        { "facespline-seq 1\nfps 24\nkey 0 au 26=1,,1=1\n", FSP_E_SYNTAX, 3 },
        { "facespline-seq 1\nfps 24\nkey 0\n", FSP_E_SYNTAX, 3 },
        { "facespline-seq 1\nfps 24\nkey 0 happy bouncy\n", FSP_E_SYNTAX, 3 },
        { "facespline-seq 1\nfps 24\nkey 0 happy smooth garbage\n", FSP_E_SYNTAX, 3 },
        { "facespline-seq 1\nfps 24\nframe 0 happy\n", FSP_E_SYNTAX, 3 },
        { "facespline-seq 1\nfps 24\nkey 0 happy\nfps 30\n", FSP_E_DUPLICATE, 4 },
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        static fsp_seq s, before;
        fsp_diag d;
        fsp_result r;
        test_poison(&s, sizeof s);
        before = s;
        memset(&d, 0, sizeof d);
        r = fsp_seq_read(&s, cases[i].text, strlen(cases[i].text), &table, &d);
        if (r != cases[i].code || d.line != cases[i].line)
            fail_msg("case %zu: got %s line %d (%s), want %s line %d", i, fsp_result_name(r),
                     d.line, d.message, fsp_result_name(cases[i].code), cases[i].line);
        assert_true(d.field[0] != '\0');
        assert_field_once(&d);
        assert_memory_equal(&s, &before, sizeof s);
    }
}

static void too_many_keys_is_too_large_at_its_line(void **state)
{
    static char text[16384];
    static fsp_seq s;
    size_t n = 0;
    int i;
    fsp_diag d;
    (void)state;
    n += (size_t)snprintf(text + n, sizeof text - n, "facespline-seq 1\nfps 24\n");
    for (i = 0; i <= FSP_SEQ_KEYS_MAX; i++)
        n += (size_t)snprintf(text + n, sizeof text - n, "key %d happy\n", i);
    assert_result(fsp_seq_read(&s, text, n, &table, &d), FSP_E_TOO_LARGE, &d);
    assert_int_equal(d.line, FSP_SEQ_KEYS_MAX + 3);
}

static void truncation_at_every_line(void **state)
{
    static const char text[] = "facespline-seq 1\nfps 24\nkey 0 neutral\nkey 0.5 au 26=1 smooth\n"
                               "key 1 happy hold\nkey 2 neutral\n";
    size_t i, len = sizeof text - 1;
    int line = 1;
    (void)state;
    for (i = 0; i < len; i++) {
        static fsp_seq s;
        fsp_diag d;
        fsp_result r;
        if (text[i] != '\n')
            continue;
        memset(&d, 0, sizeof d);
        r = fsp_seq_read(&s, text, i + 1, &table, &d);
        if (line <= 2) { /* no key yet */
            assert_result(r, FSP_E_MISSING, &d);
            assert_int_equal(d.line, line);
        } else {
            assert_ok(r, &d);
            assert_int_equal(s.nkeys, line - 2);
        }
        if (line >= 2) { /* the line cut after its keyword */
            size_t st = i;
            const char *sp;
            while (st > 0 && text[st - 1] != '\n')
                st--;
            sp = memchr(text + st, ' ', i - st);
            memset(&d, 0, sizeof d);
            r = fsp_seq_read(&s, text, (size_t)(sp - text), &table, &d);
            assert_result(r, FSP_E_SYNTAX, &d);
            assert_int_equal(d.line, line);
        }
        line++;
    }
}

/* The names are the keywords of facespline-seq(5): a written name reads back as its ease. */
static void ease_names_are_the_format_keywords(void **state)
{
    (void)state;
    assert_string_equal(fsp_ease_name(FSP_EASE_LINEAR), "linear");
    assert_string_equal(fsp_ease_name(FSP_EASE_SMOOTH), "smooth");
    assert_string_equal(fsp_ease_name(FSP_EASE_HOLD), "hold");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(keys_are_exact_at_their_frames),
        cmocka_unit_test(ease_names_are_the_format_keywords),
        cmocka_unit_test(linear_midpoint_is_the_mean_of_the_keys),
        cmocka_unit_test(smooth_has_zero_slope_at_the_keys),
        cmocka_unit_test(hold_steps_at_the_next_key),
        cmocka_unit_test(au_lists_may_span_several_words),
        cmocka_unit_test(crlf_reads_like_lf),
        cmocka_unit_test(bad_sequences_give_their_code_and_line),
        cmocka_unit_test(too_many_keys_is_too_large_at_its_line),
        cmocka_unit_test(truncation_at_every_line),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
