/* tests/test_mask.c — the canonical mask: knots, trims, evaluation, `facespline-mask 1`
 * (src/mask.c). Tessellation is tests/test_tess.c. */
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

/* ---- building files line by line ---- */



/* Control point (r, c) of the hand-made masks, exact in binary: the plane-like net
 * x = c - 7.5, y = 6 - r, z = (r mod 3) / 4, s = c / 16, t = r / 8. */
static double cpv(int r, int c, int i)
{
    switch (i) {
    case 0: return c - 7.5;
    case 1: return 6.0 - r;
    case 2: return (r % 3) / 4.0;
    case 3: return c / 16.0;
    default: return r / 8.0;
    }
}

#define CP_LINE(r, c) (5 + 16 * (r) + (c)) /* index of cp (r, c) in make_mask's test_lines */

/* Header (5 lines), then the 208 cp lines in row-major order. */
static void make_mask(test_lines *l)
{
    int r, c;
    l->n = 0;
    test_lines_add(l, "facespline-mask 1");
    test_lines_add(l, "order 4 4");
    test_lines_add(l, "size 13 16");
    test_lines_add(l, "knots-u 0 0 0 0 1 2 3 4 5 6 7 8 9 10 10 10 10");
    test_lines_add(l, "knots-w 0 0 0 0 1 2 3 4 5 6 7 8 9 10 11 12 13 13 13 13");
    for (r = 0; r < 13; r++)
        for (c = 0; c < 16; c++)
            test_lines_add(l, "cp %d %d %g %g %g %g %g", r, c, cpv(r, c, 0), cpv(r, c, 1),
                      cpv(r, c, 2), cpv(r, c, 3), cpv(r, c, 4));
}

static fsp_result read_lines(fsp_mask *m, const test_lines *l, const char *eol, fsp_diag *d)
{
    size_t len;
    char *buf = test_lines_join(l, eol, &len);
    fsp_result r = fsp_mask_read(m, buf, len, d);
    free(buf);
    return r;
}

static void expect_hand_made_cps(const fsp_mask *m)
{
    int r, c, i;
    for (r = 0; r < 13; r++)
        for (c = 0; c < 16; c++)
            for (i = 0; i < 5; i++)
                assert_true(m->cp[r][c][i] == cpv(r, c, i));
}

/* ---- knots, init ---- */

static void mask_knots_are_the_canonical_clamped_uniform_vectors(void **state)
{
    static const fsp_real u[17] = { 0, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 10, 10, 10 };
    static const fsp_real w[20] = { 0, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 13, 13, 13 };
    (void)state;
    assert_memory_equal(fsp_mask_knots_u(), u, sizeof u);
    assert_memory_equal(fsp_mask_knots_w(), w, sizeof w);
}

static void mask_init_gives_zero_points_no_trims_and_no_texture(void **state)
{
    static fsp_mask m;
    int r, c, i;
    (void)state;
    test_poison(&m, sizeof m);
    fsp_mask_init(&m);
    for (r = 0; r < 13; r++)
        for (c = 0; c < 16; c++)
            for (i = 0; i < 5; i++)
                assert_true(m.cp[r][c][i] == 0.0);
    assert_int_equal(m.ntrims, 0);
    assert_string_equal(m.texture, "");
}

/* ---- reading ---- */

static void mask_read_gives_the_control_points_of_a_hand_made_file(void **state)
{
    static fsp_mask m;
    fsp_diag d;
    (void)state;
    make_mask(&test_file_lines);
    test_poison(&m, sizeof m);
    assert_ok(read_lines(&m, &test_file_lines, "\n", &d), &d);
    expect_hand_made_cps(&m);
    assert_int_equal(m.ntrims, 0);
    assert_string_equal(m.texture, "");
}

static void mask_read_gives_trims_and_texture(void **state)
{
    static fsp_mask m;
    fsp_diag d;
    (void)state;
    make_mask(&test_file_lines);
    test_lines_add(&test_file_lines, "trim eye 4");
    test_lines_add(&test_file_lines, "3.5 4.5");
    test_lines_add(&test_file_lines, "3.5 5.5");
    test_lines_add(&test_file_lines, "10 13"); /* the domain's corner is inside [0,10] x [0,13] */
    test_lines_add(&test_file_lines, "0 0");
    test_lines_add(&test_file_lines, "texture textures/face.png");
    test_lines_add(&test_file_lines, "trim m 3");
    test_lines_add(&test_file_lines, "7 5");
    test_lines_add(&test_file_lines, "6.75 6.5");
    test_lines_add(&test_file_lines, "7 8");
    assert_ok(read_lines(&m, &test_file_lines, "\n", &d), &d);
    assert_int_equal(m.ntrims, 2);
    assert_string_equal(m.trims[0].name, "eye");
    assert_int_equal(m.trims[0].n, 4);
    assert_true(m.trims[0].uw[0][0] == 3.5 && m.trims[0].uw[0][1] == 4.5);
    assert_true(m.trims[0].uw[2][0] == 10.0 && m.trims[0].uw[2][1] == 13.0);
    assert_string_equal(m.trims[1].name, "m");
    assert_int_equal(m.trims[1].n, 3);
    assert_true(m.trims[1].uw[1][0] == 6.75 && m.trims[1].uw[1][1] == 6.5);
    assert_string_equal(m.texture, "textures/face.png");
}

static void mask_read_accepts_cps_in_any_order_with_comments_and_blank_lines(void **state)
{
    static fsp_mask a, b;
    fsp_diag d;
    int i;
    (void)state;
    make_mask(&test_file_lines);
    assert_ok(read_lines(&a, &test_file_lines, "\n", &d), &d);
    for (i = 0; i < 104; i++) { /* reverse the cp test_lines */
        char tmp[320];
        memcpy(tmp, test_file_lines.s[5 + i], sizeof tmp);
        memcpy(test_file_lines.s[5 + i], test_file_lines.s[212 - i], sizeof tmp);
        memcpy(test_file_lines.s[212 - i], tmp, sizeof tmp);
    }
    test_lines_insert(&test_file_lines, 1, "# comment");
    test_lines_insert(&test_file_lines, 2, "");
    test_lines_insert(&test_file_lines, 100, "   # indented comment");
    strcat(test_file_lines.s[50], "   # a comment after an entry");
    test_lines_add(&test_file_lines, "%s", "");
    test_lines_add(&test_file_lines, "# end");
    test_poison(&b, sizeof b);
    assert_ok(read_lines(&b, &test_file_lines, "\n", &d), &d);
    expect_hand_made_cps(&b);
    assert_memory_equal(&a, &b, sizeof a);
}

static void mask_read_gives_identical_results_for_crlf_and_lf(void **state)
{
    static fsp_mask a, b;
    fsp_diag d;
    (void)state;
    make_mask(&test_file_lines);
    test_lines_add(&test_file_lines, "trim t 3");
    test_lines_add(&test_file_lines, "1 1");
    test_lines_add(&test_file_lines, "2 1");
    test_lines_add(&test_file_lines, "2 2");
    test_lines_add(&test_file_lines, "texture a.png");
    test_poison(&a, sizeof a);
    test_poison(&b, sizeof b);
    assert_ok(read_lines(&a, &test_file_lines, "\n", &d), &d);
    assert_ok(read_lines(&b, &test_file_lines, "\r\n", &d), &d);
    assert_memory_equal(&a, &b, sizeof a);
    assert_string_equal(b.texture, "a.png"); /* not "a.png\r" */
}

static void mask_read_never_reads_past_an_unterminated_buffer(void **state)
{
    /* The last line, "texture face.png", cut to "texture face": nothing after it counts. */
    static fsp_mask m;
    size_t len;
    char *buf;
    fsp_diag d;
    (void)state;
    make_mask(&test_file_lines);
    test_lines_add(&test_file_lines, "texture face.png");
    buf = test_lines_join(&test_file_lines, "\n", &len);
    assert_ok(fsp_mask_read(&m, buf, len - 5, &d), &d);
    assert_string_equal(m.texture, "face");
    free(buf);
}

/* ---- the bad-input table ---- */

enum { SET, INSERT, DELETE, APPEND };
typedef struct bad_row {
    int op, at;
    const char *text; /* APPEND: lines separated by '|' */
    fsp_result want;
    int line;
    const char *field;
    const char *in_message; /* a substring the message must hold, or NULL */
} bad_row;

#define TRIM3 "trim a 3|1 1|2 1|2 2"

static const bad_row bad_rows[] = {
    /* magic and version */
    { SET, 0, "facespline-grid 1", FSP_E_MAGIC, 1, "magic", NULL },
    { SET, 0, "facespline-mask 3", FSP_E_VERSION, 1, "version", NULL },
    { SET, 0, "facespline-mask 2147483648", FSP_E_VERSION, 1, "version", NULL },
    { SET, 0, "facespline-mask 0", FSP_E_VERSION, 1, "version", NULL },
    { SET, 0, "facespline-mask", FSP_E_SYNTAX, 1, "version", NULL },
    /* NaN and Inf */
    { SET, CP_LINE(2, 3), "cp 2 3 0 nan 0 0 0", FSP_E_NOT_FINITE, 41, "cp", NULL },
    { SET, CP_LINE(0, 0), "cp 0 0 inf 0 0 0 0", FSP_E_NOT_FINITE, 6, "cp", NULL },
    { SET, CP_LINE(12, 15), "cp 12 15 0 0 0 0 1e400", FSP_E_NOT_FINITE, 213, "cp", NULL },
    { SET, 3, "knots-u 0 0 0 0 1 2 3 4 5 6 7 8 9 nan 10 10 10", FSP_E_NOT_FINITE, 4, "knots-u", NULL },
    { APPEND, 0, "trim a 3|0 0|inf 1|1 1", FSP_E_NOT_FINITE, 216, "trim u", NULL },
    { APPEND, 0, "trim a 3|0 0|1 -nan|1 1", FSP_E_NOT_FINITE, 216, "trim w", NULL },
    /* huge counts */
    { APPEND, 0, "trim a 1000000000", FSP_E_TOO_LARGE, 214, "trim", NULL },
    { APPEND, 0, "trim a 99999999999999999999", FSP_E_TOO_LARGE, 214, "trim", NULL },
    { APPEND, 0, "trim a 129", FSP_E_TOO_LARGE, 214, "trim", NULL },
    { APPEND, 0, "trim a 2|0 0|1 1", FSP_E_RANGE, 214, "trim", NULL },
    { APPEND, 0, "trim a -3", FSP_E_RANGE, 214, "trim", NULL },
    { SET, 2, "size 100000 100000", FSP_E_UNSUPPORTED, 3, "size", NULL },
    { SET, 2, "size 13 99999999999999999999", FSP_E_TOO_LARGE, 3, "size", NULL },
    { APPEND, 0, TRIM3 "|trim b 3|1 1|2 1|2 2|trim c 3|1 1|2 1|2 2|trim d 3|1 1|2 1|2 2|"
                 "trim e 3|1 1|2 1|2 2|trim f 3|1 1|2 1|2 2|trim g 3|1 1|2 1|2 2|"
                 "trim h 3|1 1|2 1|2 2|trim i 3|1 1|2 1|2 2",
      FSP_E_TOO_LARGE, 214 + 32, "trim", NULL },
    { APPEND, 0, "trim a_name_of_exactly_32_characters_ 3|1 1|2 1|2 2", FSP_E_TOO_LARGE, 214, "trim", NULL },
    /* non-canonical order, size, knots */
    { SET, 1, "order 3 4", FSP_E_UNSUPPORTED, 2, "order", NULL },
    { SET, 1, "order 4 5", FSP_E_UNSUPPORTED, 2, "order", NULL },
    { SET, 2, "size 16 13", FSP_E_UNSUPPORTED, 3, "size", NULL },
    { SET, 2, "size 13 17", FSP_E_UNSUPPORTED, 3, "size", NULL },
    { SET, 3, "knots-u 0 0 0 0 1 2 3 4 5 6 7 8 9 10 10 10 11", FSP_E_UNSUPPORTED, 4, "knots-u", NULL },
    { SET, 3, "knots-u 0 0 0 0 0.5 2 3 4 5 6 7 8 9 10 10 10 10", FSP_E_UNSUPPORTED, 4, "knots-u", NULL },
    { SET, 4, "knots-w 0 0 0 0 1 2 3 4 5 6 7 8 9 10 11 12 13 13 13 14", FSP_E_UNSUPPORTED, 5, "knots-w", NULL },
    { SET, 4, "knots-w 0 0 0 1 2 3 4 5 6 7 8 9 10 11 12 13 13 13 13 13", FSP_E_UNSUPPORTED, 5, "knots-w", NULL },
    { SET, 4, "knots-w 0 0 0 0 1 2 3 4 5 6 7 8 9 10 11 12 13 13 13", FSP_E_SYNTAX, 5, "knots-w", NULL },
    /* out of range */
    { SET, CP_LINE(0, 0), "cp 13 0 0 0 0 0 0", FSP_E_RANGE, 6, "cp", NULL },
    { SET, CP_LINE(0, 0), "cp 0 16 0 0 0 0 0", FSP_E_RANGE, 6, "cp", NULL },
    { SET, CP_LINE(0, 0), "cp -1 0 0 0 0 0 0", FSP_E_RANGE, 6, "cp", NULL },
    { APPEND, 0, "trim a 3|0 0|10.5 1|1 1", FSP_E_RANGE, 216, "trim", NULL },
    { APPEND, 0, "trim a 3|0 0|-0.001 1|1 1", FSP_E_RANGE, 216, "trim", NULL },
    { APPEND, 0, "trim a 3|0 0|1 1|1 13.0001", FSP_E_RANGE, 217, "trim", NULL },
    { APPEND, 0, "trim a 3|0 0|1 1|1 -1e-300", FSP_E_RANGE, 217, "trim", NULL },
    /* trailing garbage and malformed entries */
    { SET, CP_LINE(0, 0), "cp 0 0 -7.5 6 0 0 0 9", FSP_E_SYNTAX, 6, "cp", NULL },
    { SET, CP_LINE(0, 1), "cp 0 1 1 2 3 4", FSP_E_SYNTAX, 7, "cp", NULL },
    { SET, CP_LINE(0, 1), "cp 0 x 1 2 3 4 5", FSP_E_SYNTAX, 7, "cp", NULL },
    { SET, 1, "order 4 4 4", FSP_E_SYNTAX, 2, "order", NULL },
    { SET, 4, "knots-w 0 0 0 0 1 2 3 4 5 6 7 8 9 10 11 12 13 13 13 13 13", FSP_E_SYNTAX, 5, "knots-w", NULL },
    { APPEND, 0, "texture a b", FSP_E_SYNTAX, 214, "texture", NULL },
    { APPEND, 0, "texture", FSP_E_SYNTAX, 214, "texture", NULL },
    { APPEND, 0, "trim a 3 x|1 1|2 1|2 2", FSP_E_SYNTAX, 214, "trim", NULL },
    { APPEND, 0, "trim a 3|1 1 1|2 1|2 2", FSP_E_SYNTAX, 215, "trim", NULL },
    { APPEND, 0, "trim a 3|1 1|cp 0 0 0 0 0 0 0|2 2", FSP_E_SYNTAX, 216, "trim u", NULL },
    { APPEND, 0, "colour 1 2 3", FSP_E_SYNTAX, 214, "colour", "colour" },
    { INSERT, 1, "cpx 0 0 1 2 3 4 5", FSP_E_SYNTAX, 2, "cpx", NULL },
    /* duplicates */
    { INSERT, 3, "size 13 16", FSP_E_DUPLICATE, 4, "size", NULL },
    { INSERT, 2, "order 4 4", FSP_E_DUPLICATE, 3, "order", NULL },
    { SET, CP_LINE(0, 1), "cp 0 0 1 2 3 4 5", FSP_E_DUPLICATE, 7, "cp", "(0, 0)" },
    { APPEND, 0, TRIM3 "|" TRIM3, FSP_E_DUPLICATE, 218, "trim", "'a'" },
    { APPEND, 0, "texture a.png|texture b.png", FSP_E_DUPLICATE, 215, "texture", NULL },
    /* missing entries: reported at the last line, naming what is missing */
    { DELETE, CP_LINE(7, 3), NULL, FSP_E_MISSING, 212, "cp", "(7, 3)" },
    { DELETE, CP_LINE(0, 0), NULL, FSP_E_MISSING, 212, "cp", "(0, 0)" },
    { DELETE, CP_LINE(12, 15), NULL, FSP_E_MISSING, 212, "cp", "(12, 15)" },
    { DELETE, 1, NULL, FSP_E_MISSING, 212, "order", NULL },
    { DELETE, 2, NULL, FSP_E_MISSING, 212, "size", NULL },
    { DELETE, 3, NULL, FSP_E_MISSING, 212, "knots-u", NULL },
    { DELETE, 4, NULL, FSP_E_MISSING, 212, "knots-w", NULL },
    /* truncated inside a trim: the line after the last one */
    { APPEND, 0, "trim a 4|0 0|1 1", FSP_E_TRUNCATED, 217, "trim", "2 of 4" },
};

/* The overlay section, on a version-2 file (line 1 set to "facespline-mask 2"; the
 * appended lines start at 214). "overlay m 1 5 7 3 6" has 1 x 3 free control points. */
#define OV3 "overlay m 1 5 7 3 6|0 0 1 2 3|0 1 4 5 6|0 2 7 8 9"
static const bad_row bad_overlay_rows[] = {
    /* NaN and Inf */
    { APPEND, 0, "overlay m 1 5 7 3 6|0 0 nan 2 3", FSP_E_NOT_FINITE, 215, "overlay offset", NULL },
    { APPEND, 0, "overlay m 1 5 7 3 6|0 0 1 2 3|0 1 4 -inf 6", FSP_E_NOT_FINITE, 216, "overlay offset", NULL },
    { APPEND, 0, "overlay m 1 5 7 3 6|0 0 1 2 1e999", FSP_E_NOT_FINITE, 215, "overlay offset", NULL },
    /* huge counts and out of range */
    { APPEND, 0, "overlay m 2 0 10 0 13", FSP_E_TOO_LARGE, 214, "overlay", "1813" },
    { APPEND, 0, "overlay m 99999999999999999999 5 7 3 6", FSP_E_RANGE, 214, "overlay level", NULL },
    { APPEND, 0, "overlay m 3 5 7 3 6", FSP_E_RANGE, 214, "overlay level", NULL },
    { APPEND, 0, "overlay m 0 5 7 3 6", FSP_E_RANGE, 214, "overlay level", NULL },
    { APPEND, 0, "overlay m 1 5 11 3 6", FSP_E_RANGE, 214, "overlay spans", NULL },
    { APPEND, 0, "overlay m 1 5 7 3 14", FSP_E_RANGE, 214, "overlay spans", NULL },
    { APPEND, 0, "overlay m 1 -1 7 3 6", FSP_E_RANGE, 214, "overlay spans", NULL },
    { APPEND, 0, "overlay m 1 7 5 3 6", FSP_E_RANGE, 214, "overlay", NULL },
    { APPEND, 0, "overlay m 1 5 6 3 6", FSP_E_RANGE, 214, "overlay", "no free control point" },
    { APPEND, 0, "overlay m 1 5 7 3 6|0 3 1 2 3", FSP_E_RANGE, 215, "overlay column", NULL },
    { APPEND, 0, "overlay m 1 5 7 3 6|1 0 1 2 3", FSP_E_RANGE, 215, "overlay row", NULL },
    { APPEND, 0, "overlay a 1 0 2 0 2|0 0 0 0 0|overlay b 1 0 2 0 2|0 0 0 0 0|"
                 "overlay c 1 0 2 0 2|0 0 0 0 0|overlay d 1 0 2 0 2|0 0 0 0 0|overlay e 1 0 2 0 2",
      FSP_E_TOO_LARGE, 222, "overlay", NULL },
    /* order, duplicates, truncation */
    { APPEND, 0, "overlay m 1 5 7 3 6|0 1 1 2 3", FSP_E_ORDER, 215, "overlay", "(0, 0) was due" },
    { APPEND, 0, "overlay m 1 5 7 3 6|0 0 1 2 3|0 0 1 2 3", FSP_E_ORDER, 216, "overlay", NULL },
    { APPEND, 0, OV3 "|" OV3, FSP_E_DUPLICATE, 218, "overlay", "'m' level 1" },
    { APPEND, 0, "overlay m 1 5 7 3 6|0 0 1 2 3", FSP_E_TRUNCATED, 216, "overlay", "1 of 3" },
    { APPEND, 0, "overlay m 1 5 7 3 6|0 0 1 2 3|texture a.png", FSP_E_SYNTAX, 216, "overlay row", NULL },
    /* trailing garbage and malformed entries */
    { APPEND, 0, "overlay m 1 5 7 3 6 7", FSP_E_SYNTAX, 214, "overlay", NULL },
    { APPEND, 0, "overlay m 1 5 7 3", FSP_E_SYNTAX, 214, "overlay spans", NULL },
    { APPEND, 0, "overlay m 1 5 7 3 6|0 0 1 2 3 4", FSP_E_SYNTAX, 215, "overlay", NULL },
    { APPEND, 0, "overlay m 1 5 7 3 6|0 0 1 2", FSP_E_SYNTAX, 215, "overlay offset", NULL },
    { APPEND, 0, "overlay m 1 5 7 3 6|0 0 1 2 x", FSP_E_SYNTAX, 215, "overlay offset", NULL },
    { APPEND, 0, "overlay m.x 1 5 7 3 6|0 0 1 2 3", FSP_E_SYNTAX, 214, "overlay", NULL },
    { APPEND, 0, "overlay", FSP_E_SYNTAX, 214, "overlay", NULL },
    /* in a version-1 file overlays are refused, naming the version they need */
    { SET, 0, "facespline-mask 1", FSP_E_VERSION, 214, "overlay", "facespline-mask 2" },
};

static void apply_row(test_lines *l, const bad_row *b)
{
    char tmp[1024], *p, *bar;
    switch (b->op) {
    case SET: test_lines_set(l, b->at, b->text); break;
    case INSERT: test_lines_insert(l, b->at, b->text); break;
    case DELETE: test_lines_delete(l, b->at); break;
    default:
        snprintf(tmp, sizeof tmp, "%s", b->text);
        for (p = tmp; p; p = bar ? bar + 1 : NULL) {
            bar = strchr(p, '|');
            if (bar)
                *bar = '\0';
            test_lines_add(l, "%s", p);
        }
    }
}

/* Reads LINES (row I of a bad-input table: CRLF on odd rows) and asserts row B's code, line,
 * field and message text, and that the failing read left the (poisoned) mask as it was. */
static void expect_bad_read(test_lines *lines, const bad_row *b, size_t i)
{
    static fsp_mask m, ref;
    fsp_diag d;
    fsp_result r;
    memset(&d, 0x5a, sizeof d);
    test_poison(&m, sizeof m);
    test_poison(&ref, sizeof ref);
    r = read_lines(&m, lines, i % 2 ? "\r\n" : "\n", &d);
    if (r != b->want || d.line != b->line || strcmp(d.field, b->field) != 0 ||
        (b->in_message && !strstr(d.message, b->in_message)))
        print_error("row %zu (%s): got %s line %d field '%s' (%s), want %s line %d field '%s'\n",
                    i, b->text ? b->text : "delete", fsp_result_name(r), d.line, d.field, d.message,
                    fsp_result_name(b->want), b->line, b->field);
    assert_result(r, b->want, &d);
    assert_int_equal(d.line, b->line);
    assert_string_equal(d.field, b->field);
    if (b->in_message)
        assert_non_null(strstr(d.message, b->in_message));
    assert_memory_equal(&m, &ref, sizeof m); /* a failing read leaves the mask */
}

static void mask_read_rejects_each_row_of_the_bad_input_table_with_its_code_and_line(void **state)
{
    size_t i;
    (void)state;
    for (i = 0; i < sizeof bad_rows / sizeof bad_rows[0]; i++) {
        const bad_row *b = &bad_rows[i];
        make_mask(&test_file_lines);
        apply_row(&test_file_lines, b);
        expect_bad_read(&test_file_lines, b, i);
    }
}

static void mask_read_rejects_each_row_of_the_overlay_table_with_its_code_and_line(void **state)
{
    size_t i;
    (void)state;
    for (i = 0; i < sizeof bad_overlay_rows / sizeof bad_overlay_rows[0]; i++) {
        const bad_row *b = &bad_overlay_rows[i];
        make_mask(&test_file_lines);
        test_lines_set(&test_file_lines, 0, "facespline-mask 2");
        if (b->op == SET) { /* the version-1 row: an overlay that is good in version 2 */
            apply_row(&test_file_lines, &(bad_row){ APPEND, 0, OV3, FSP_OK, 0, "", NULL });
            apply_row(&test_file_lines, b);
        } else {
            apply_row(&test_file_lines, b);
        }
        expect_bad_read(&test_file_lines, b, i);
    }
}

static void mask_read_gives_overlays_of_a_hand_made_version_2_file(void **state)
{
    static fsp_mask m;
    fsp_diag d;
    (void)state;
    make_mask(&test_file_lines);
    test_lines_set(&test_file_lines, 0, "facespline-mask 2");
    apply_row(&test_file_lines, &(bad_row){ APPEND, 0, OV3 "|overlay m 2 5 6 3 5|0 0 -1 -2 -3|0 1 0 0 0.5|"
                                                          "0 2 0 0 0|0 3 0 0 0|0 4 0 0 0",
                                            FSP_OK, 0, "", NULL });
    assert_ok(read_lines(&m, &test_file_lines, "\r\n", &d), &d);
    expect_hand_made_cps(&m);
    assert_int_equal(m.noverlays, 2);
    assert_string_equal(m.overlays[0].name, "m");
    assert_int_equal(m.overlays[0].level, 1);
    assert_int_equal(m.overlays[0].rows, 1);
    assert_int_equal(m.overlays[0].cols, 3);
    assert_int_equal(m.overlays[1].level, 2);
    assert_int_equal(m.overlays[1].rows, 1);  /* 1 span * 4 - 3 */
    assert_int_equal(m.overlays[1].cols, 5);  /* 2 spans * 4 - 3 */
    assert_int_equal(m.overlays[1].first, 3);
    assert_near(m.ocp[1][1], 5.0, 0);
    assert_near(m.ocp[2][2], 9.0, 0);
    assert_near(m.ocp[3][2], -3.0, 0);
    assert_near(m.ocp[4][2], 0.5, 0);
}

/* fsp_mask_read_within at FLT_MAX: a value above it in magnitude, in any of x y z s t of a
 * control point or in an overlay offset, is refused at its line, column and coordinate, the
 * mask untouched; FLT_MAX itself is taken, and fsp_mask_read takes the same files. */
static fsp_result read_lines_within(fsp_mask *m, const test_lines *l, fsp_diag *d)
{
    size_t len;
    char *buf = test_lines_join(l, "\n", &len);
    fsp_result r = fsp_mask_read_within(m, buf, len, FLT_MAX, d);
    free(buf);
    return r;
}

static void mask_read_within_refuses_values_beyond_the_bound_naming_line_and_coordinate(void **state)
{
    static fsp_mask m, before;
    static const char *const field[5] = { "cp x", "cp y", "cp z", "cp s", "cp t" };
    char line[128];
    fsp_diag d;
    int k;
    (void)state;
    for (k = 0; k < 5; k++) {
        make_mask(&test_file_lines);
        int i;
        strcpy(line, "cp 4 9");
        for (i = 0; i < 5; i++) /* value k at column 8 + 2k: "cp 4 9 " and k values "0 " */
            strcat(line, i != k ? " 0" : k % 2 ? " -3.5e38" : " 3.5e38");
        test_lines_set(&test_file_lines, CP_LINE(4, 9), line);
        memset(&m, 0x5a, sizeof m);
        before = m;
        assert_result(read_lines_within(&m, &test_file_lines, &d), FSP_E_RANGE, &d);
        assert_int_equal(d.line, CP_LINE(4, 9) + 1);
        assert_int_equal(d.column, 8 + 2 * k);
        assert_string_equal(d.field, field[k]);
        assert_non_null(strstr(d.message, "3.40282e+38"));
        assert_memory_equal(&m, &before, sizeof m);
        assert_ok(read_lines(&m, &test_file_lines, "\n", &d), &d);
        assert_near(m.cp[4][9][k], k % 2 ? -3.5e38 : 3.5e38, 0);
    }
    make_mask(&test_file_lines);
    test_lines_set(&test_file_lines, CP_LINE(4, 9), "cp 4 9 3.4028234663852886e+38 0 0 0 -3.4028234663852886e+38");
    assert_ok(read_lines_within(&m, &test_file_lines, &d), &d);
    assert_near(m.cp[4][9][0], FLT_MAX, 0);
    /* the second offset line of overlay m (line 216), its third value */
    make_mask(&test_file_lines);
    test_lines_set(&test_file_lines, 0, "facespline-mask 2");
    apply_row(&test_file_lines, &(bad_row){ APPEND, 0, "overlay m 1 5 7 3 6|0 0 1 2 3|0 1 4 5 -1e39|0 2 7 8 9",
                                            FSP_OK, 0, "", NULL });
    memset(&m, 0x5a, sizeof m);
    before = m;
    assert_result(read_lines_within(&m, &test_file_lines, &d), FSP_E_RANGE, &d);
    assert_int_equal(d.line, 216);
    assert_int_equal(d.column, 9);
    assert_string_equal(d.field, "overlay offset");
    assert_memory_equal(&m, &before, sizeof m);
    assert_ok(read_lines(&m, &test_file_lines, "\n", &d), &d);
}

static void mask_read_gives_the_index_of_a_duplicated_or_missing_control_point(void **state)
{
    static fsp_mask m;
    fsp_diag d;
    (void)state;
    make_mask(&test_file_lines);
    test_lines_set(&test_file_lines, CP_LINE(2, 3), "cp 1 5 0 0 0 0 0");
    assert_result(read_lines(&m, &test_file_lines, "\n", &d), FSP_E_DUPLICATE, &d);
    assert_string_equal(d.field, "cp");
    assert_int_equal(d.index, 1 * 16 + 5);
    make_mask(&test_file_lines);
    test_lines_delete(&test_file_lines, CP_LINE(2, 3));
    assert_result(read_lines(&m, &test_file_lines, "\n", &d), FSP_E_MISSING, &d);
    assert_string_equal(d.field, "cp");
    assert_int_equal(d.index, 2 * 16 + 3);
    make_mask(&test_file_lines);
    test_lines_set(&test_file_lines, 0, "facespline-mask 3");
    assert_result(read_lines(&m, &test_file_lines, "\n", &d), FSP_E_VERSION, &d);
    assert_int_equal(d.index, -1);
}

static void mask_read_rejects_empty_input_and_nul_bytes_in_names(void **state)
{
    static fsp_mask m;
    fsp_diag d;
    size_t len;
    char *buf, *p;
    (void)state;
    buf = test_exact_copy("", 0);
    assert_result(fsp_mask_read(&m, buf, 0, &d), FSP_E_TRUNCATED, &d);
    assert_int_equal(d.line, 1);
    assert_string_equal(d.field, "magic");
    free(buf);
    /* "cp\0..." is not the keyword cp */
    make_mask(&test_file_lines);
    test_lines_set(&test_file_lines, CP_LINE(0, 0), "cp#0 0 -7.5 6 0 0 0");
    buf = test_lines_join(&test_file_lines, "\n", &len);
    p = strstr(buf, "cp#0");
    p[2] = '\0';
    assert_result(fsp_mask_read(&m, buf, len, &d), FSP_E_SYNTAX, &d);
    assert_int_equal(d.line, 6);
    free(buf);
    /* a NUL in a trim name would make it "" on reading, and unreadable when written */
    make_mask(&test_file_lines);
    test_lines_add(&test_file_lines, "trim #x 3");
    test_lines_add(&test_file_lines, "1 1");
    test_lines_add(&test_file_lines, "2 1");
    test_lines_add(&test_file_lines, "2 2");
    buf = test_lines_join(&test_file_lines, "\n", &len);
    p = strstr(buf, "#x");
    p[0] = '\0';
    assert_result(fsp_mask_read(&m, buf, len, &d), FSP_E_SYNTAX, &d);
    assert_int_equal(d.line, 214);
    assert_string_equal(d.field, "trim");
    free(buf);
}

static void mask_read_rejects_every_truncation_at_a_line_end_before_a_complete_file(void **state)
{
    /* Header (5 lines), 208 cps (lines 6..213), a 4-point trim (214..218), a texture (219).
     * Every cp line is required, so a prefix of k lines with k <= 212 is missing something:
     * the first missing header entry, or else cp ((k - 5) / 16, (k - 5) % 16). k = 213 is a
     * valid mask without trims; 214..217 end inside the trim; 218 is valid with the trim;
     * 219 is the whole file. */
    static const char *const head[4] = { "order", "size", "knots-u", "knots-w" };
    static fsp_mask m;
    size_t len, i;
    char *full;
    int k = 0;
    (void)state;
    make_mask(&test_file_lines);
    test_lines_add(&test_file_lines, "trim eye 4");
    test_lines_add(&test_file_lines, "3.5 4.5");
    test_lines_add(&test_file_lines, "3.5 5.5");
    test_lines_add(&test_file_lines, "4.5 5.5");
    test_lines_add(&test_file_lines, "4.5 4.5");
    test_lines_add(&test_file_lines, "texture face.png");
    full = test_lines_join(&test_file_lines, "\n", &len);
    for (i = 0; i < len; i++) {
        char *prefix;
        fsp_diag d;
        fsp_result r;
        if (full[i] != '\n')
            continue;
        k++;
        prefix = test_exact_copy(full, i + 1);
        memset(&d, 0, sizeof d);
        test_poison(&m, sizeof m);
        r = fsp_mask_read(&m, prefix, i + 1, &d);
        if (k <= 4) {
            assert_result(r, FSP_E_MISSING, &d);
            assert_string_equal(d.field, head[k - 1]);
            assert_int_equal(d.line, k);
        } else if (k <= 212) {
            char want[32];
            snprintf(want, sizeof want, "(%d, %d)", (k - 5) / 16, (k - 5) % 16);
            assert_result(r, FSP_E_MISSING, &d);
            assert_string_equal(d.field, "cp");
            assert_non_null(strstr(d.message, want));
            assert_int_equal(d.line, k);
        } else if (k == 213) {
            assert_ok(r, &d);
            assert_int_equal(m.ntrims, 0);
        } else if (k <= 217) {
            assert_result(r, FSP_E_TRUNCATED, &d);
            assert_int_equal(d.line, k + 1);
            assert_string_equal(d.field, "trim");
        } else if (k == 218) {
            assert_ok(r, &d);
            assert_int_equal(m.ntrims, 1);
            assert_string_equal(m.texture, "");
        } else {
            assert_ok(r, &d);
            assert_string_equal(m.texture, "face.png");
        }
        free(prefix);
    }
    assert_int_equal(k, 219);
    free(full);
}

static void mask_read_rejects_every_truncation_inside_an_overlay(void **state)
{
    /* Header and cps (lines 1..213), an overlay of 3 control points (214..217), a
     * texture (218): a prefix ending on 214..216 is truncated at the next line. */
    static fsp_mask m;
    size_t len, i;
    char *full;
    int k = 0;
    (void)state;
    make_mask(&test_file_lines);
    test_lines_set(&test_file_lines, 0, "facespline-mask 2");
    apply_row(&test_file_lines, &(bad_row){ APPEND, 0, OV3 "|texture face.png", FSP_OK, 0, "", NULL });
    full = test_lines_join(&test_file_lines, "\n", &len);
    for (i = 0; i < len; i++) {
        char *prefix;
        fsp_diag d;
        fsp_result r;
        if (full[i] != '\n')
            continue;
        k++;
        if (k < 213)
            continue; /* the plain mask's prefixes: the test above */
        prefix = test_exact_copy(full, i + 1);
        memset(&d, 0, sizeof d);
        test_poison(&m, sizeof m);
        r = fsp_mask_read(&m, prefix, i + 1, &d);
        if (k == 213) {
            assert_ok(r, &d);
            assert_int_equal(m.noverlays, 0);
        } else if (k <= 216) {
            char want[32];
            snprintf(want, sizeof want, "%d of 3", k - 214);
            assert_result(r, FSP_E_TRUNCATED, &d);
            assert_int_equal(d.line, k + 1);
            assert_string_equal(d.field, "overlay");
            assert_non_null(strstr(d.message, want));
        } else {
            assert_ok(r, &d);
            assert_int_equal(m.noverlays, 1);
            assert_string_equal(m.texture, k == 218 ? "face.png" : "");
        }
        free(prefix);
    }
    assert_int_equal(k, 218);
    free(full);
}

/* ---- writing ---- */

static void mask_write_gives_the_documented_header(void **state)
{
    static fsp_mask m;
    tool_membuf out = { 0 };
    (void)state;
    fsp_mask_init(&m);
    m.cp[0][0][0] = 0.5;
    assert_ok(fsp_mask_write(&m, tool_membuf_sink, &out), NULL);
    /* the header lines of DESIGN.md's example */
    assert_memory_equal(out.data, "facespline-mask 1\norder 4 4\nsize 13 16", 37);
    assert_non_null(strstr(out.data, "\nknots-u 0 0 0 0 1 2 3 4 5 6 7 8 9 10 10 10 10\n"));
    assert_non_null(strstr(out.data, "\nknots-w 0 0 0 0 1 2 3 4 5 6 7 8 9 10 11 12 13 13 13 13\n"));
    assert_non_null(strstr(out.data, "\ncp 0 0 0.5 0 0 0 0\n"));
    assert_non_null(strstr(out.data, "\ncp 12 15 0 0 0 0 0\n"));
    assert_null(strstr(out.data, "trim"));
    assert_null(strstr(out.data, "texture"));
    tool_membuf_free(&out);
}

static double wide_random(test_rng *rng)
{
    double v = test_rng_uniform(rng, -1.0, 1.0);
    switch (test_rng_next(rng) % 5) {
    case 0: return v * 1e-150;
    case 1: return v * 1e150;
    case 2: return (double)(int)(v * 64.0) / 8.0;
    default: return v;
    }
}

static void mask_write_then_read_gives_bit_identical_random_masks(void **state)
{
    static fsp_mask a, b;
    test_rng rng = { 2024 };
    int trial, r, c, i, k;
    (void)state;
    for (trial = 0; trial < 10; trial++) {
        tool_membuf out = { 0 };
        fsp_diag d;
        char *buf;
        fsp_mask_init(&a);
        for (r = 0; r < 13; r++)
            for (c = 0; c < 16; c++)
                for (i = 0; i < 5; i++)
                    a.cp[r][c][i] = wide_random(&rng);
        a.ntrims = (int)(test_rng_next(&rng) % (FSP_TRIM_MAX + 1));
        for (k = 0; k < a.ntrims; k++) {
            fsp_trim *t = &a.trims[k];
            snprintf(t->name, sizeof t->name, "trim_%d_of_%d", k, trial);
            t->n = 3 + (int)(test_rng_next(&rng) % (FSP_TRIM_MAX_POINTS - 2));
            for (i = 0; i < t->n; i++) {
                t->uw[i][0] = test_rng_uniform(&rng, 0.0, 10.0);
                t->uw[i][1] = i == 0 ? 13.0 : test_rng_uniform(&rng, 0.0, 13.0);
            }
        }
        if (trial % 2)
            snprintf(a.texture, sizeof a.texture, "textures/face-%d.png", trial);
        if (trial % 3) { /* overlays on two of three: the file becomes version 2 */
            int rect[4], level, n;
            for (level = 1; level <= 2; level++) {
                assert_true(fsp_refine_region_rect(trial % 2 ? "mouth" : "eyes", level, rect));
                assert_ok(fsp_refine_add(&a, trial % 2 ? "mouth" : "eyes", level, rect, &d), &d);
            }
            n = fsp_refine_cp_count(&a);
            for (i = 0; i < n; i++)
                for (k = 0; k < 3; k++)
                    a.ocp[i][k] = wide_random(&rng);
        }
        assert_ok(fsp_mask_write(&a, tool_membuf_sink, &out), NULL);
        assert_memory_equal(out.data, trial % 3 ? "facespline-mask 2\n" : "facespline-mask 1\n", 18);
        buf = test_exact_copy(out.data, out.len);
        test_poison(&b, sizeof b);
        assert_ok(fsp_mask_read(&b, buf, out.len, &d), &d);
        assert_memory_equal(b.cp, a.cp, sizeof a.cp);
        assert_int_equal(b.ntrims, a.ntrims);
        for (k = 0; k < a.ntrims; k++) {
            assert_string_equal(b.trims[k].name, a.trims[k].name);
            assert_int_equal(b.trims[k].n, a.trims[k].n);
            assert_memory_equal(b.trims[k].uw, a.trims[k].uw, sizeof a.trims[k].uw[0] * (size_t)a.trims[k].n);
        }
        assert_string_equal(b.texture, a.texture);
        assert_int_equal(b.noverlays, a.noverlays);
        assert_memory_equal(b.overlays, a.overlays, sizeof a.overlays);
        assert_memory_equal(b.ocp, a.ocp, sizeof a.ocp);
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

static void mask_write_reports_a_failing_sink_as_io(void **state)
{
    static fsp_mask m;
    (void)state;
    fsp_mask_init(&m);
    assert_int_equal(fsp_mask_write(&m, failing_sink, NULL), FSP_E_IO);
}

/* ---- trims ---- */

static void mask_default_trims_hold_the_eye_and_mouth_centres(void **state)
{
    static fsp_mask m;
    (void)state;
    fsp_mask_init(&m);
    m.ntrims = 5; /* replaced, not appended to */
    fsp_mask_default_trims(&m);
    assert_int_equal(m.ntrims, 3);
    assert_true(fsp_mask_trim_at(&m, 4.0, 5.0) >= 0);
    assert_true(fsp_mask_trim_at(&m, 4.0, 8.0) >= 0);
    assert_true(fsp_mask_trim_at(&m, 7.0, 6.5) >= 0);
    assert_int_equal(fsp_mask_trim_at(&m, 2.0, 6.5), -1);
    /* three different holes, and not the whole face */
    assert_true(fsp_mask_trim_at(&m, 4.0, 5.0) != fsp_mask_trim_at(&m, 4.0, 8.0));
    assert_true(fsp_mask_trim_at(&m, 4.0, 5.0) != fsp_mask_trim_at(&m, 7.0, 6.5));
    assert_true(fsp_mask_trim_at(&m, 4.0, 8.0) != fsp_mask_trim_at(&m, 7.0, 6.5));
    assert_int_equal(fsp_mask_trim_at(&m, 0.0, 0.0), -1);
    assert_int_equal(fsp_mask_trim_at(&m, 4.0, 6.5), -1); /* between the eyes */
    assert_int_equal(fsp_mask_trim_at(&m, 5.5, 6.5), -1); /* between eyes and mouth */
    assert_int_equal(fsp_mask_trim_at(&m, 10.0, 13.0), -1);
}

static void mask_trim_at_uses_the_even_odd_rule_on_a_hand_made_polygon(void **state)
{
    /* A square 1..3 x 1..3 and, as a second trim, a self-crossing bow tie (crossing at (6, 6)). */
    static fsp_mask m;
    (void)state;
    fsp_mask_init(&m);
    m.ntrims = 2;
    m.trims[0].n = 4;
    m.trims[0].uw[0][0] = 1; m.trims[0].uw[0][1] = 1;
    m.trims[0].uw[1][0] = 3; m.trims[0].uw[1][1] = 1;
    m.trims[0].uw[2][0] = 3; m.trims[0].uw[2][1] = 3;
    m.trims[0].uw[3][0] = 1; m.trims[0].uw[3][1] = 3;
    m.trims[1].n = 4;
    m.trims[1].uw[0][0] = 5; m.trims[1].uw[0][1] = 5;
    m.trims[1].uw[1][0] = 7; m.trims[1].uw[1][1] = 7;
    m.trims[1].uw[2][0] = 7; m.trims[1].uw[2][1] = 5;
    m.trims[1].uw[3][0] = 5; m.trims[1].uw[3][1] = 7;
    assert_int_equal(fsp_mask_trim_at(&m, 2, 2), 0);
    assert_int_equal(fsp_mask_trim_at(&m, 2.9, 1.1), 0);
    assert_int_equal(fsp_mask_trim_at(&m, 3.5, 2), -1);
    assert_int_equal(fsp_mask_trim_at(&m, 2, 0.5), -1);
    /* the lobes are the triangles (6,6)-(5,5)-(5,7) and (6,6)-(7,7)-(7,5) */
    assert_int_equal(fsp_mask_trim_at(&m, 5.5, 6), 1);
    assert_int_equal(fsp_mask_trim_at(&m, 6.5, 6), 1);
    assert_int_equal(fsp_mask_trim_at(&m, 6, 5.5), -1); /* beside the crossing */
    assert_int_equal(fsp_mask_trim_at(&m, 6, 6.5), -1);
    assert_int_equal(fsp_mask_trim_at(&m, 8, 6), -1);
}

static void mask_trim_remove_drops_the_named_trim_and_keeps_the_others_in_order(void **state)
{
    /* A closed eye's trim removed from the canonical three: the ellipse round (4, 8) is
     * gone, (4, 8) is skin, the right eye and the mouth are the same polygons as before in
     * the same order, and the freed slot is zero. */
    static fsp_mask m, before, zero;
    (void)state;
    fsp_mask_init(&m);
    fsp_mask_default_trims(&m);
    before = m;
    assert_ok(fsp_mask_trim_remove(&m, "left_eye"), NULL);
    assert_int_equal(m.ntrims, 2);
    assert_memory_equal(&m.trims[0], &before.trims[0], sizeof m.trims[0]);
    assert_memory_equal(&m.trims[1], &before.trims[2], sizeof m.trims[0]);
    assert_memory_equal(&m.trims[2], &zero.trims[0], sizeof m.trims[0]);
    assert_int_equal(fsp_mask_trim_at(&m, 4.0, 8.0), -1);
    assert_int_equal(fsp_mask_trim_at(&m, 4.0, 5.0), 0);
    assert_int_equal(fsp_mask_trim_at(&m, 7.0, 6.5), 1);
    /* a name it does not have, or only the start of one: refused, nothing changed */
    before = m;
    assert_result(fsp_mask_trim_remove(&m, "left_eye"), FSP_E_UNKNOWN_NAME, NULL);
    assert_result(fsp_mask_trim_remove(&m, "right"), FSP_E_UNKNOWN_NAME, NULL);
    assert_memory_equal(&m, &before, sizeof m);
    /* the first of several, then the last one */
    assert_ok(fsp_mask_trim_remove(&m, "right_eye"), NULL);
    assert_int_equal(m.ntrims, 1);
    assert_string_equal(m.trims[0].name, "mouth");
    assert_ok(fsp_mask_trim_remove(&m, "mouth"), NULL);
    assert_int_equal(m.ntrims, 0);
    assert_int_equal(fsp_mask_trim_at(&m, 7.0, 6.5), -1);
}

static void mask_without_eye_trims_is_written_and_read_back(void **state)
{
    /* Both eyes closed: a mask whose only trim is the mouth (and one with none) is a file
     * the reader takes back as it was. */
    static fsp_mask m, back;
    fsp_diag d;
    int k;
    (void)state;
    for (k = 0; k < 2; k++) {
        tool_membuf out = { 0 };
        test_plane_mask(&m, 1);
        fsp_mask_default_trims(&m);
        assert_ok(fsp_mask_trim_remove(&m, "right_eye"), NULL);
        assert_ok(fsp_mask_trim_remove(&m, "left_eye"), NULL);
        if (k)
            assert_ok(fsp_mask_trim_remove(&m, "mouth"), NULL);
        assert_ok(fsp_mask_write(&m, tool_membuf_sink, &out), NULL);
        test_poison(&back, sizeof back);
        assert_ok(fsp_mask_read(&back, out.data, out.len, &d), &d);
        assert_int_equal(back.ntrims, 1 - k);
        if (!k) {
            assert_string_equal(back.trims[0].name, "mouth");
            assert_int_equal(back.trims[0].n, m.trims[0].n);
        }
        assert_int_equal(fsp_mask_trim_at(&back, 4.0, 5.0), -1);
        assert_int_equal(fsp_mask_trim_at(&back, 7.0, 6.5), k ? -1 : 0);
        tool_membuf_free(&out);
    }
}

/* A trim made by fsp_mask_trim_spline from n points, its trim poisoned first. */
static fsp_result spline_of(fsp_trim *t, const fsp_real (*uw)[2], int n, int steps)
{
    test_poison(t, sizeof *t);
    return fsp_mask_trim_spline(t, "mouth", uw, n, steps);
}

static void mask_trim_spline_passes_its_points_and_rounds_a_regular_octagon(void **state)
{
    /* Eight points of a circle (radius 0.5 round (7, 6.5)): equal chords, so the centripetal
     * knots are uniform and each span is the uniform Catmull-Rom segment, whose midpoint is
     * (-P0 + 9 P1 + 9 P2 - P3) / 16: on the bisector of its span at radius
     * 0.5 (9 cos(pi/8) - cos(3 pi/8)) / 8 = 0.49576... */
    static fsp_trim t;
    fsp_real uw[8][2];
    const double pi = 3.14159265358979323846, r = 0.5;
    const double mid = r * (9 * cos(pi / 8) - cos(3 * pi / 8)) / 8;
    int i;
    (void)state;
    for (i = 0; i < 8; i++) {
        uw[i][0] = 7 + r * cos(pi / 4 * i);
        uw[i][1] = 6.5 + r * sin(pi / 4 * i);
    }
    assert_ok(spline_of(&t, (const fsp_real(*)[2])uw, 8, 12), NULL);
    assert_string_equal(t.name, "mouth");
    assert_int_equal(t.n, 96);
    for (i = 0; i < 8; i++) {
        double a = pi / 4 * (i + 0.5);
        assert_true(t.uw[12 * i][0] == uw[i][0] && t.uw[12 * i][1] == uw[i][1]);
        assert_near(t.uw[12 * i + 6][0], 7 + mid * cos(a), 1e-12);
        assert_near(t.uw[12 * i + 6][1], 6.5 + mid * sin(a), 1e-12);
    }
    /* every vertex between the inscribed octagon (radius r cos(pi / 8)) and the circle */
    for (i = 0; i < 96; i++) {
        double d = hypot(t.uw[i][0] - 7, t.uw[i][1] - 6.5);
        assert_true(d >= r * cos(pi / 8) - 1e-12 && d <= r + 1e-12);
    }
}

static void mask_trim_spline_gives_no_loop_where_a_short_chord_meets_long_ones(void **state)
{
    /* A lens with one chord a hundredth of the others (an inner lip corner point next to
     * its neighbour): uniform knots send the short span out beyond its neighbours and
     * back across the outline, a loop; centripetal knots keep it simple. The polygon is
     * a hole round the middle, and the short span stays within its own points' reach. */
    static fsp_trim t;
    static fsp_mask m;
    const fsp_real uw[6][2] = { { 7.0, 5.0 }, { 7.01, 5.0 }, { 7.5, 6.5 },
                                { 7.0, 8.0 }, { 6.5, 6.5 }, { 6.8, 5.3 } };
    int i;
    (void)state;
    assert_ok(spline_of(&t, uw, 6, 16), NULL);
    for (i = 0; i <= 16; i++) /* span 0 -> 1, and vertex 16 is point 1 */
        assert_true(hypot(t.uw[i][0] - 7.005, t.uw[i][1] - 5.0) <= 0.02);
    fsp_mask_init(&m);
    m.ntrims = 1;
    m.trims[0] = t;
    assert_int_equal(fsp_mask_trim_at(&m, 7.0, 6.5), 0);
    assert_int_equal(fsp_mask_trim_at(&m, 7.0, 8.2), -1);
    assert_int_equal(fsp_mask_trim_at(&m, 7.0, 4.8), -1);
    assert_int_equal(fsp_mask_trim_at(&m, 8.0, 6.5), -1);
}

static void mask_trim_spline_refuses_bad_outlines_and_leaves_the_trim_alone(void **state)
{
    static fsp_trim t, poison;
    fsp_real sq[4][2] = { { 6, 5 }, { 6, 8 }, { 8, 8 }, { 8, 5 } };
    const fsp_real bow[4][2] = { { 6, 5 }, { 8, 8 }, { 6, 8 }, { 8, 5 } };
    const fsp_real twice[4][2] = { { 6, 5 }, { 6, 8 }, { 6, 8 }, { 8, 5 } };
    const fsp_real edge[4][2] = { { 0, 5 }, { 0.5, 8 }, { 2, 8 }, { 2, 5 } };
    (void)state;
    test_poison(&poison, sizeof poison);
    assert_result(spline_of(&t, (const fsp_real(*)[2])sq, 2, 12), FSP_E_RANGE, NULL);
    assert_memory_equal(&t, &poison, sizeof t);
    assert_result(spline_of(&t, (const fsp_real(*)[2])sq, 4, 0), FSP_E_RANGE, NULL);
    assert_memory_equal(&t, &poison, sizeof t);
    assert_result(spline_of(&t, (const fsp_real(*)[2])sq, 4, 33), FSP_E_RANGE, NULL);
    assert_memory_equal(&t, &poison, sizeof t);
    assert_ok(spline_of(&t, (const fsp_real(*)[2])sq, 4, 32), NULL); /* 128 vertices: the most */
    assert_int_equal(t.n, FSP_TRIM_MAX_POINTS);
    sq[2][1] = NAN;
    assert_result(spline_of(&t, (const fsp_real(*)[2])sq, 4, 12), FSP_E_NOT_FINITE, NULL);
    assert_memory_equal(&t, &poison, sizeof t);
    sq[2][1] = INFINITY;
    assert_result(spline_of(&t, (const fsp_real(*)[2])sq, 4, 12), FSP_E_NOT_FINITE, NULL);
    assert_memory_equal(&t, &poison, sizeof t);
    assert_result(spline_of(&t, bow, 4, 12), FSP_E_DEGENERATE, NULL);
    assert_memory_equal(&t, &poison, sizeof t);
    assert_result(spline_of(&t, twice, 4, 12), FSP_E_DEGENERATE, NULL);
    assert_memory_equal(&t, &poison, sizeof t);
    /* on the domain's edge u = 0 the rounded corner bulges past it: not a trim a file holds */
    assert_result(spline_of(&t, edge, 4, 12), FSP_E_RANGE, NULL);
    assert_memory_equal(&t, &poison, sizeof t);
}

/* ---- evaluation and features ---- */

static void mask_eval_interpolates_the_corner_control_points(void **state)
{
    static fsp_mask m;
    fsp_real p[5];
    int i;
    (void)state;
    test_plane_mask(&m, 1);
    /* clamped knots: the surface passes through the four corner control points */
    fsp_mask_eval(&m, 0.0, 0.0, p, NULL, NULL);
    for (i = 0; i < 5; i++)
        assert_near(p[i], m.cp[0][0][i], 1e-14);
    fsp_mask_eval(&m, 10.0, 13.0, p, NULL, NULL);
    for (i = 0; i < 5; i++)
        assert_near(p[i], m.cp[12][15][i], 1e-14);
    fsp_mask_eval(&m, 10.0, 0.0, p, NULL, NULL);
    for (i = 0; i < 5; i++)
        assert_near(p[i], m.cp[12][0][i], 1e-14);
}

static void mask_feature_points_are_the_pinned_control_points(void **state)
{
    static fsp_mask m;
    fsp_real p[FSP_FEATURE_COUNT][3];
    (void)state;
    test_plane_mask(&m, 1);
    fsp_mask_feature_points(&m, p);
    /* (row, col) = (5, 6), (5, 9), (8, 6), (8, 9): x = col - 7.5, y = 6 - row */
    assert_near(p[FSP_RIGHT_EYE][0], -1.5, 0);
    assert_near(p[FSP_RIGHT_EYE][1], 1.0, 0);
    assert_near(p[FSP_LEFT_EYE][0], 1.5, 0);
    assert_near(p[FSP_RIGHT_MOUTH][1], -2.0, 0);
    assert_near(p[FSP_LEFT_MOUTH][0], 1.5, 0);
    assert_near(p[FSP_LEFT_MOUTH][2], m.cp[8][9][2], 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(mask_knots_are_the_canonical_clamped_uniform_vectors),
        cmocka_unit_test(mask_init_gives_zero_points_no_trims_and_no_texture),
        cmocka_unit_test(mask_read_gives_the_control_points_of_a_hand_made_file),
        cmocka_unit_test(mask_read_gives_trims_and_texture),
        cmocka_unit_test(mask_read_accepts_cps_in_any_order_with_comments_and_blank_lines),
        cmocka_unit_test(mask_read_gives_identical_results_for_crlf_and_lf),
        cmocka_unit_test(mask_read_never_reads_past_an_unterminated_buffer),
        cmocka_unit_test(mask_read_rejects_each_row_of_the_bad_input_table_with_its_code_and_line),
        cmocka_unit_test(mask_read_rejects_each_row_of_the_overlay_table_with_its_code_and_line),
        cmocka_unit_test(mask_read_gives_overlays_of_a_hand_made_version_2_file),
        cmocka_unit_test(mask_read_rejects_every_truncation_inside_an_overlay),
        cmocka_unit_test(mask_read_gives_the_index_of_a_duplicated_or_missing_control_point),
        cmocka_unit_test(mask_read_rejects_empty_input_and_nul_bytes_in_names),
        cmocka_unit_test(mask_read_rejects_every_truncation_at_a_line_end_before_a_complete_file),
        cmocka_unit_test(mask_write_gives_the_documented_header),
        cmocka_unit_test(mask_write_then_read_gives_bit_identical_random_masks),
        cmocka_unit_test(mask_write_reports_a_failing_sink_as_io),
        cmocka_unit_test(mask_default_trims_hold_the_eye_and_mouth_centres),
        cmocka_unit_test(mask_trim_at_uses_the_even_odd_rule_on_a_hand_made_polygon),
        cmocka_unit_test(mask_trim_remove_drops_the_named_trim_and_keeps_the_others_in_order),
        cmocka_unit_test(mask_without_eye_trims_is_written_and_read_back),
        cmocka_unit_test(mask_trim_spline_passes_its_points_and_rounds_a_regular_octagon),
        cmocka_unit_test(mask_trim_spline_gives_no_loop_where_a_short_chord_meets_long_ones),
        cmocka_unit_test(mask_trim_spline_refuses_bad_outlines_and_leaves_the_trim_alone),
        cmocka_unit_test(mask_eval_interpolates_the_corner_control_points),
        cmocka_unit_test(mask_feature_points_are_the_pinned_control_points),
        cmocka_unit_test(mask_read_within_refuses_values_beyond_the_bound_naming_line_and_coordinate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
