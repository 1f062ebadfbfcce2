/* tests/test_scan.c — the range grid and its `facespline-grid 1` format (src/scan.c). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

/* The suite's scans hold the largest grid (main gives them the memory). */
static fsp_scan scan_a, scan_b, scan_ref;

/* Fills everything a read may write — the scalars and the whole memory — with the poison
 * pattern; the memory pointers and capacity stay. */
static void poison_scan(fsp_scan *s)
{
    size_t n = (size_t)s->capacity;
    s->rows = s->cols = s->has_color = s->has_cylinder = -77;
    test_poison(s->cylinder, sizeof s->cylinder);
    test_poison(s->xyz, sizeof s->xyz[0] * n);
    test_poison(s->rgb, sizeof s->rgb[0] * n);
    test_poison(s->valid, n);
}

static void expect_same_scan(const fsp_scan *a, const fsp_scan *b);

/* a and b (of equal capacity) hold the same bytes in every field and all their memory. */
static void expect_identical_bytes(const fsp_scan *a, const fsp_scan *b)
{
    size_t n = (size_t)a->capacity;
    assert_int_equal(a->capacity, b->capacity);
    assert_int_equal(a->rows, b->rows);
    assert_int_equal(a->cols, b->cols);
    assert_int_equal(a->has_color, b->has_color);
    assert_int_equal(a->has_cylinder, b->has_cylinder);
    assert_memory_equal(a->cylinder, b->cylinder, sizeof a->cylinder);
    assert_memory_equal(a->xyz, b->xyz, sizeof a->xyz[0] * n);
    assert_memory_equal(a->rgb, b->rgb, sizeof a->rgb[0] * n);
    assert_memory_equal(a->valid, b->valid, n);
}

/* ---- building files line by line ---- */



/* Sample (r, c) of the hand-made grids: values exact in binary, so the expected doubles
 * are known without parsing: x = c / 4, y = -r / 2, z = (r + c) / 8, colour r/8, c/8, 1. */
static double sx(int r, int c) { (void)r; return c / 4.0; }
static double sy(int r, int c) { (void)c; return -r / 2.0; }
static double sz(int r, int c) { return (r + c) / 8.0; }

/* A valid grid: header, size, optional cylinder, rows x cols samples (sample `gap` is
 * "nan" when gap >= 0). Samples start at line index 2 + has_cylinder. */
static void make_grid(test_lines *l, int rows, int cols, int color, int cylinder, int gap)
{
    int r, c;
    l->n = 0;
    test_lines_add(l, "facespline-grid 1");
    test_lines_add(l, "size %d %d", rows, cols);
    if (cylinder)
        test_lines_add(l, "cylinder 0.5 -0.25 -1.5 0.125");
    for (r = 0; r < rows; r++)
        for (c = 0; c < cols; c++) {
            if (r * cols + c == gap)
                test_lines_add(l, "nan");
            else if (color)
                test_lines_add(l, "%g %g %g %g %g 1", sx(r, c), sy(r, c), sz(r, c), r / 8.0, c / 8.0);
            else
                test_lines_add(l, "%g %g %g", sx(r, c), sy(r, c), sz(r, c));
        }
}

static fsp_result read_lines(fsp_scan *s, const test_lines *l, const char *eol, fsp_diag *d)
{
    size_t len;
    char *buf = test_lines_join(l, eol, &len);
    fsp_result r = fsp_scan_read(s, buf, len, d);
    free(buf);
    return r;
}

static fsp_result read_text(fsp_scan *s, const char *text, fsp_diag *d)
{
    size_t len = strlen(text);
    char *buf = test_exact_copy(text, len);
    fsp_result r = fsp_scan_read(s, buf, len, d);
    free(buf);
    return r;
}

/* ---- valid input ---- */

static void scan_read_gives_the_samples_colours_and_cylinder_of_a_small_grid(void **state)
{
    fsp_diag d;
    int r, c;
    (void)state;
    make_grid(&test_file_lines, 4, 5, 1, 1, 7);
    poison_scan(&scan_a);
    assert_ok(read_lines(&scan_a, &test_file_lines, "\n", &d), &d);
    assert_int_equal(scan_a.rows, 4);
    assert_int_equal(scan_a.cols, 5);
    assert_int_equal(scan_a.has_color, 1);
    assert_int_equal(scan_a.has_cylinder, 1);
    assert_true(scan_a.cylinder[0] == 0.5 && scan_a.cylinder[1] == -0.25 &&
                scan_a.cylinder[2] == -1.5 && scan_a.cylinder[3] == 0.125);
    for (r = 0; r < 4; r++)
        for (c = 0; c < 5; c++) {
            int i = r * 5 + c;
            if (i == 7) {
                assert_int_equal(scan_a.valid[i], 0);
                continue;
            }
            assert_int_equal(scan_a.valid[i], 1);
            assert_true(scan_a.xyz[i][0] == sx(r, c));
            assert_true(scan_a.xyz[i][1] == sy(r, c));
            assert_true(scan_a.xyz[i][2] == sz(r, c));
            assert_true(scan_a.rgb[i][0] == (float)(r / 8.0));
            assert_true(scan_a.rgb[i][1] == (float)(c / 8.0));
            assert_true(scan_a.rgb[i][2] == 1.0f);
        }
    assert_int_equal(fsp_scan_count_valid(&scan_a), 19);
}

static void scan_read_accepts_a_grid_without_colour_or_cylinder(void **state)
{
    fsp_diag d;
    (void)state;
    make_grid(&test_file_lines, 3, 2, 0, 0, -1);
    assert_ok(read_lines(&scan_a, &test_file_lines, "\n", &d), &d);
    assert_int_equal(scan_a.has_color, 0);
    assert_int_equal(scan_a.has_cylinder, 0);
    assert_int_equal(fsp_scan_count_valid(&scan_a), 6);
    assert_true(scan_a.xyz[5][0] == sx(2, 1) && scan_a.xyz[5][2] == sz(2, 1));
}

static void scan_read_accepts_comments_blank_lines_and_cylinder_before_size(void **state)
{
    static const char text[] =
        "facespline-grid 1 # a comment on the header\n"
        "\n"
        "# a whole-line comment\n"
        "cylinder 1 2 3 4\n"
        "   size 1 2   # rows cols\n"
        "\t\n"
        "nan # missing\n"
        "\n"
        "  0.5 -0.5 2  \n"
        "# trailing comment";
    fsp_diag d;
    (void)state;
    assert_ok(read_text(&scan_a, text, &d), &d);
    assert_int_equal(scan_a.rows, 1);
    assert_int_equal(scan_a.cols, 2);
    assert_int_equal(scan_a.valid[0], 0);
    assert_int_equal(scan_a.valid[1], 1);
    assert_true(scan_a.xyz[1][0] == 0.5 && scan_a.xyz[1][1] == -0.5 && scan_a.xyz[1][2] == 2.0);
    assert_true(scan_a.cylinder[3] == 4.0);
}

static void scan_read_gives_identical_results_for_crlf_and_lf(void **state)
{
    fsp_diag d;
    (void)state;
    make_grid(&test_file_lines, 6, 7, 1, 1, 11);
    poison_scan(&scan_a);
    poison_scan(&scan_b);
    assert_ok(read_lines(&scan_a, &test_file_lines, "\n", &d), &d);
    assert_ok(read_lines(&scan_b, &test_file_lines, "\r\n", &d), &d);
    expect_identical_bytes(&scan_a, &scan_b);
}

static void scan_read_never_reads_past_an_unterminated_buffer(void **state)
{
    static const char text[] = "facespline-grid 1\nsize 1 1\n0 0 0.5"; /* no final LF */
    fsp_diag d;
    (void)state;
    assert_ok(read_text(&scan_a, text, &d), &d); /* read_text gives exactly strlen bytes */
    assert_true(scan_a.xyz[0][2] == 0.5);
    /* The same bytes followed by more digits in memory: only the length counts. */
    {
        static const char longer[] = "facespline-grid 1\nsize 1 1\n0 0 0.5999";
        char *buf = test_exact_copy(longer, sizeof text - 1);
        assert_ok(fsp_scan_read(&scan_a, buf, sizeof text - 1, &d), &d);
        assert_true(scan_a.xyz[0][2] == 0.5);
        free(buf);
    }
}

static void scan_read_accepts_the_largest_grid_and_rejects_one_more_row(void **state)
{
    /* 512 x 512 "nan" lines: the maximum the header allows. */
    const size_t n = 512u * 512u;
    const char head[] = "facespline-grid 1\nsize 512 512\n";
    size_t len = sizeof head - 1 + 4 * n, i;
    char *buf = malloc(len);
    fsp_diag d;
    (void)state;
    assert_non_null(buf);
    memcpy(buf, head, sizeof head - 1);
    for (i = 0; i < n; i++)
        memcpy(buf + sizeof head - 1 + 4 * i, "nan\n", 4);
    assert_ok(fsp_scan_read(&scan_a, buf, len, &d), &d);
    assert_int_equal(scan_a.rows * scan_a.cols, 512 * 512);
    assert_int_equal(fsp_scan_count_valid(&scan_a), 0);
    memcpy(buf + 18, "size 513 512", 12);
    assert_result(fsp_scan_read(&scan_a, buf, len, &d), FSP_E_TOO_LARGE, &d);
    assert_int_equal(d.line, 2);
    free(buf);
}

/* ---- the bad-input table ---- */

typedef struct bad_row {
    const char *text;
    fsp_result want;
    int line;
    const char *field;
} bad_row;

static const bad_row bad_rows[] = {
    /* empty, magic, version */
    { "", FSP_E_TRUNCATED, 1, "magic" },
    { "facespline-mask 1\nsize 1 1\n0 0 0\n", FSP_E_MAGIC, 1, "magic" },
    { "FACESPLINE-GRID 1\nsize 1 1\n0 0 0\n", FSP_E_MAGIC, 1, "magic" },
    { "facespline-grid 2\nsize 1 1\n0 0 0\n", FSP_E_VERSION, 1, "version" },
    { "facespline-grid 99999999999\nsize 1 1\n0 0 0\n", FSP_E_VERSION, 1, "version" },
    { "facespline-grid 1 2\nsize 1 1\n0 0 0\n", FSP_E_SYNTAX, 1, "version" },
    /* NaN and Inf: "nan" alone marks a missing sample, inside a sample it is not finite */
    { "facespline-grid 1\nsize 1 2\n0 nan 0\n0 0 0\n", FSP_E_NOT_FINITE, 3, "xyz" },
    { "facespline-grid 1\nsize 1 1\ninf 0 0\n", FSP_E_NOT_FINITE, 3, "xyz" },
    { "facespline-grid 1\nsize 1 1\n0 0 -1e999\n", FSP_E_NOT_FINITE, 3, "xyz" },
    { "facespline-grid 1\nsize 1 1\n0 0 0 0.5 inf 0.5\n", FSP_E_NOT_FINITE, 3, "rgb" },
    { "facespline-grid 1\nsize 1 1\n0 0 0 NaN 0 0\n", FSP_E_NOT_FINITE, 3, "rgb" },
    { "facespline-grid 1\ncylinder 0 0 nan 0\nsize 1 1\n0 0 0\n", FSP_E_NOT_FINITE, 2, "cylinder" },
    { "facespline-grid 1\nsize 1 1\n-nan\n", FSP_E_NOT_FINITE, 3, "xyz" },
    /* huge counts */
    { "facespline-grid 1\nsize 100000 100000\n", FSP_E_TOO_LARGE, 2, "size" },
    { "facespline-grid 1\nsize 513 1\n", FSP_E_TOO_LARGE, 2, "size" },
    { "facespline-grid 1\nsize 1 513\n", FSP_E_TOO_LARGE, 2, "size" },
    { "facespline-grid 1\nsize 4 99999999999999999999\n", FSP_E_TOO_LARGE, 2, "size" },
    { "facespline-grid 1\nsize 2147483648 4\n", FSP_E_TOO_LARGE, 2, "size" },
    { "facespline-grid 1\nsize 0 4\n", FSP_E_RANGE, 2, "size" },
    { "facespline-grid 1\nsize 4 -4\n", FSP_E_RANGE, 2, "size" },
    { "facespline-grid 1\nsize 4\n", FSP_E_SYNTAX, 2, "size" },
    { "facespline-grid 1\nsize four 4\n", FSP_E_SYNTAX, 2, "size" },
    /* trailing garbage after an entry */
    { "facespline-grid 1\nsize 1 1 1\n0 0 0\n", FSP_E_SYNTAX, 2, "size" },
    { "facespline-grid 1\ncylinder 1 2 3 4 5\nsize 1 1\n0 0 0\n", FSP_E_SYNTAX, 2, "cylinder" },
    { "facespline-grid 1\nsize 1 1\nnan x\n", FSP_E_SYNTAX, 3, "sample" },
    { "facespline-grid 1\nsize 1 1\n0 0 0 1 1 1 7\n", FSP_E_SYNTAX, 3, "sample" },
    { "facespline-grid 1\nsize 1 1\n0 0 0junk\n", FSP_E_SYNTAX, 3, "xyz" },
    { "facespline-grid 1\nsize 1 1\n0 0 0\n0 0 0\n", FSP_E_SYNTAX, 4, "sample" },
    { "facespline-grid 1\nsize 1 1\nnan\nnan\n", FSP_E_SYNTAX, 4, "sample" },
    /* wrong number of values, mixed colour */
    { "facespline-grid 1\nsize 1 1\n0 0\n", FSP_E_SYNTAX, 3, "xyz" },
    { "facespline-grid 1\nsize 1 1\n0 0 0 1\n", FSP_E_SYNTAX, 3, "rgb" },
    { "facespline-grid 1\nsize 1 2\n0 0 0 1 1 1\n0 0 0\n", FSP_E_SYNTAX, 4, "rgb" },
    { "facespline-grid 1\nsize 1 3\n0 0 0\nnan\n0 0 0 1 1 1\n", FSP_E_SYNTAX, 5, "rgb" },
    /* duplicates, missing entries */
    { "facespline-grid 1\nsize 1 1\nsize 1 1\n0 0 0\n", FSP_E_DUPLICATE, 3, "size" },
    { "facespline-grid 1\ncylinder 0 0 0 0\nsize 1 1\ncylinder 0 0 0 0\n0 0 0\n",
      FSP_E_DUPLICATE, 4, "cylinder" },
    { "facespline-grid 1\n0 0 0\n", FSP_E_MISSING, 2, "size" },
    { "facespline-grid 1\ncylinder 0 0 0 0\nnan\n", FSP_E_MISSING, 3, "size" },
    /* out of range: colour outside 0..1 */
    { "facespline-grid 1\nsize 1 1\n0 0 0 1.5 0 0\n", FSP_E_RANGE, 3, "rgb" },
    { "facespline-grid 1\nsize 1 1\n0 0 0 0 0 -0.001\n", FSP_E_RANGE, 3, "rgb" },
    /* truncated: the line after the last one is reported */
    { "facespline-grid 1\n", FSP_E_TRUNCATED, 2, "size" },
    { "facespline-grid 1\nsize 2 2\n", FSP_E_TRUNCATED, 3, "sample" },
    { "facespline-grid 1\nsize 2 2\n0 0 0\nnan\n0 0 0", FSP_E_TRUNCATED, 6, "sample" },
    { "facespline-grid 1\nsize 1 1\n0 0 1e\n", FSP_E_SYNTAX, 3, "xyz" },
};

static void scan_read_rejects_each_row_of_the_bad_input_table_with_its_code_and_line(void **state)
{
    size_t i;
    (void)state;
    for (i = 0; i < sizeof bad_rows / sizeof bad_rows[0]; i++) {
        const bad_row *b = &bad_rows[i];
        fsp_diag d;
        memset(&d, 0x5a, sizeof d);
        poison_scan(&scan_a);
        poison_scan(&scan_ref);
        if (read_text(&scan_a, b->text, &d) != b->want || d.line != b->line ||
            strcmp(d.field, b->field) != 0) {
            print_error("row %zu: %s\n", i, b->text);
            print_error("  want %s line %d field '%s'\n", fsp_result_name(b->want), b->line,
                        b->field);
        }
        assert_result(read_text(&scan_a, b->text, &d), b->want, &d);
        assert_int_equal(d.line, b->line);
        assert_string_equal(d.field, b->field);
        assert_true(d.message[0] != '\0');
        /* a failing read leaves the scan as it was, byte for byte */
        expect_identical_bytes(&scan_a, &scan_ref);
    }
}

static void scan_read_rejects_a_wrong_version_on_line_1(void **state)
{
    fsp_diag d;
    (void)state;
    make_grid(&test_file_lines, 2, 2, 0, 0, -1);
    test_lines_set(&test_file_lines, 0, "facespline-grid 3");
    assert_result(read_lines(&scan_a, &test_file_lines, "\n", &d), FSP_E_VERSION, &d);
    assert_int_equal(d.line, 1);
    assert_int_equal(d.index, -1); /* the header names no sample */
    assert_int_equal(d.column, 17);
    assert_string_equal(d.field, "version");
}

static void scan_read_reports_the_line_of_a_bad_sample_counting_comments(void **state)
{
    fsp_diag d;
    (void)state;
    make_grid(&test_file_lines, 3, 3, 0, 1, -1);
    test_lines_insert(&test_file_lines, 4, "# a comment line");
    test_lines_insert(&test_file_lines, 5, "");
    test_lines_set(&test_file_lines, 8, "1 2 x"); /* sample 3 (after the cylinder line), physical line 9 */
    assert_result(read_lines(&scan_a, &test_file_lines, "\r\n", &d), FSP_E_SYNTAX, &d);
    assert_int_equal(d.line, 9);
    assert_int_equal(d.column, 5);
    assert_string_equal(d.field, "xyz");
    assert_int_equal(d.index, 3); /* the fourth sample: row 1, col 0 of 3 x 3 */
}

static void scan_read_rejects_every_truncation_at_a_line_end(void **state)
{
    /* A grid file of header, size, cylinder and 12 sample lines: every sample line is
     * required, so no prefix that stops before the last sample is a valid file. Each
     * prefix of k whole lines must say the input ends, at line k + 1. */
    size_t len, i;
    char *full;
    fsp_diag d;
    int eol;
    (void)state;
    for (eol = 0; eol < 2; eol++) {
        make_grid(&test_file_lines, 3, 4, 1, 1, 5);
        full = test_lines_join(&test_file_lines, eol ? "\r\n" : "\n", &len);
        int k = 0;
        for (i = 0; i < len; i++) {
            char *prefix;
            if (full[i] != '\n')
                continue;
            k++;
            if (i + 1 == len)
                break; /* the whole file */
            prefix = test_exact_copy(full, i + 1);
            memset(&d, 0, sizeof d);
            poison_scan(&scan_a);
            assert_result(fsp_scan_read(&scan_a, prefix, i + 1, &d), FSP_E_TRUNCATED, &d);
            assert_int_equal(d.line, k + 1);
            assert_string_equal(d.field, k == 1 ? "size" : "sample");
            free(prefix);
        }
        assert_int_equal(k, 15);
        assert_ok(fsp_scan_read(&scan_a, full, len, &d), &d);
        free(full);
    }
}

/* ---- init, write, round trip ---- */

static void scan_init_gives_an_empty_grid_in_memory_sized_by_the_grid(void **state)
{
    /* Exactly fsp_scan_bytes, at an odd address, from malloc: AddressSanitizer catches
     * any sample stored past the memory the size query asked for. */
    size_t need = fsp_scan_bytes(3, 4);
    unsigned char *mem = malloc(need + 1);
    fsp_scan s;
    int i;
    (void)state;
    assert_non_null(mem);
    test_poison(mem, need + 1);
    test_poison(&s, sizeof s);
    assert_ok(fsp_scan_init(&s, 3, 4, mem + 1, need), NULL);
    assert_int_equal(s.rows, 3);
    assert_int_equal(s.cols, 4);
    assert_int_equal(s.capacity, 12);
    assert_int_equal(s.has_color, 0);
    assert_int_equal(s.has_cylinder, 0);
    assert_int_equal(fsp_scan_count_valid(&s), 0);
    for (i = 0; i < 12; i++) {
        assert_near(s.xyz[i][0], 0.0, 0.0);
        assert_near(s.rgb[i][2], 0.0, 0.0);
        s.xyz[i][0] = s.xyz[i][1] = s.xyz[i][2] = i;
        s.rgb[i][0] = s.rgb[i][1] = s.rgb[i][2] = 0.5f;
        s.valid[i] = 1;
    }
    assert_int_equal(fsp_scan_count_valid(&s), 12);
    for (i = 0; i < 12; i++)
        assert_near(s.xyz[i][2], (double)i, 0.0); /* no array overlaps another */
    free(mem);
}

static void scan_bytes_is_what_the_samples_hold(void **state)
{
    /* 24 bytes of point, 12 of colour and a flag per sample, at most 15 bytes of slack:
     * a 512 x 512 full head about 9.7 MB, Fran's 49 x 45 under 82 kB. */
    (void)state;
    assert_true(fsp_scan_bytes(512, 512) >= 37u * 512u * 512u);
    assert_true(fsp_scan_bytes(512, 512) <= 37u * 512u * 512u + 15u);
    assert_true(fsp_scan_bytes(49, 45) >= 37u * 49u * 45u);
    assert_true(fsp_scan_bytes(49, 45) <= 37u * 49u * 45u + 15u);
    assert_true(fsp_scan_bytes(1, 1) >= 37u);
}

static void scan_init_rejects_bad_sizes_and_short_memory_leaving_the_scan(void **state)
{
    static unsigned char mem[4096];
    fsp_scan s, ref;
    (void)state;
    assert_int_equal(fsp_scan_bytes(0, 4), 0);
    assert_int_equal(fsp_scan_bytes(4, 0), 0);
    assert_int_equal(fsp_scan_bytes(4, 513), 0);
    assert_int_equal(fsp_scan_bytes(513, 4), 0);
    assert_int_equal(fsp_scan_bytes(-1, 4), 0);
    test_poison(&s, sizeof s);
    test_poison(&ref, sizeof ref);
    assert_int_equal(fsp_scan_init(&s, 0, 4, mem, sizeof mem), FSP_E_RANGE);
    assert_int_equal(fsp_scan_init(&s, 4, 513, mem, sizeof mem), FSP_E_RANGE);
    assert_int_equal(fsp_scan_init(&s, 513, 4, mem, sizeof mem), FSP_E_RANGE);
    assert_int_equal(fsp_scan_init(&s, 4, 4, NULL, sizeof mem), FSP_E_BUFFER);
    assert_int_equal(fsp_scan_init(&s, 4, 4, mem, fsp_scan_bytes(4, 4) - 1), FSP_E_BUFFER);
    assert_int_equal(fsp_scan_init(&s, 20, 20, mem, sizeof mem), FSP_E_BUFFER);
    assert_memory_equal(&s, &ref, sizeof s);
}

static void scan_reset_reshapes_within_the_capacity_only(void **state)
{
    static unsigned char mem[4096];
    fsp_scan s;
    (void)state;
    assert_ok(fsp_scan_init(&s, 6, 8, mem, sizeof mem), NULL);
    s.valid[5] = 1;
    s.has_color = 1;
    assert_ok(fsp_scan_reset(&s, 12, 4), NULL); /* 48 samples: exactly the capacity */
    assert_int_equal(s.rows, 12);
    assert_int_equal(s.cols, 4);
    assert_int_equal(s.capacity, 48);
    assert_int_equal(s.has_color, 0);
    assert_int_equal(fsp_scan_count_valid(&s), 0);
    s.valid[5] = 1;
    assert_int_equal(fsp_scan_reset(&s, 7, 7), FSP_E_BUFFER);
    assert_int_equal(fsp_scan_reset(&s, 0, 7), FSP_E_RANGE);
    assert_int_equal(s.rows, 12);
    assert_int_equal(s.valid[5], 1);
}

static void scan_copy_copies_the_samples_not_the_pointers(void **state)
{
    static unsigned char small_mem[2048];
    fsp_scan small;
    (void)state;
    make_grid(&test_file_lines, 4, 5, 1, 1, 7);
    assert_ok(read_lines(&scan_a, &test_file_lines, "\n", NULL), NULL);
    poison_scan(&scan_b);
    assert_ok(fsp_scan_copy(&scan_b, &scan_a), NULL);
    assert_true(scan_b.xyz != scan_a.xyz);
    expect_same_scan(&scan_a, &scan_b);
    scan_a.xyz[3][0] = 99.0;
    assert_near(scan_b.xyz[3][0], sx(0, 3), 0.0);
    assert_ok(fsp_scan_init(&small, 2, 9, small_mem, sizeof small_mem), NULL);
    assert_int_equal(fsp_scan_copy(&small, &scan_a), FSP_E_BUFFER); /* 20 > 18 samples */
    assert_int_equal(small.rows, 2);
}

static void scan_read_size_gives_the_header_size_before_any_memory(void **state)
{
    fsp_diag d;
    int rows = -1, cols = -1;
    size_t len;
    char *buf;
    (void)state;
    make_grid(&test_file_lines, 4, 5, 0, 1, -1);
    test_lines_insert(&test_file_lines, 1, "# cylinder first, then the size");
    buf = test_lines_join(&test_file_lines, "\r\n", &len);
    assert_ok(fsp_scan_read_size(&rows, &cols, buf, len, &d), &d);
    assert_int_equal(rows, 4);
    assert_int_equal(cols, 5);
    free(buf);
    rows = cols = -1;
    assert_result(fsp_scan_read_size(&rows, &cols, "facespline-grid 1\nsize 513 1\n", 29, &d),
                  FSP_E_TOO_LARGE, &d);
    assert_int_equal(d.line, 2);
    assert_result(fsp_scan_read_size(&rows, &cols, "facespline-mask 1\n", 18, &d), FSP_E_MAGIC, &d);
    assert_result(fsp_scan_read_size(&rows, &cols, "", 0, &d), FSP_E_TRUNCATED, &d);
    assert_result(fsp_scan_read_size(&rows, &cols, "facespline-grid 1\n0 0 0\n", 24, &d),
                  FSP_E_MISSING, &d);
    assert_int_equal(rows, -1);
    assert_int_equal(cols, -1);
}

static void scan_read_rejects_a_grid_larger_than_the_memory_leaving_the_scan(void **state)
{
    static unsigned char mem[4096];
    fsp_scan s, ref;
    static unsigned char ref_mem[4096];
    fsp_diag d;
    (void)state;
    assert_ok(fsp_scan_init(&s, 4, 4, mem, sizeof mem), NULL);
    assert_ok(fsp_scan_init(&ref, 4, 4, ref_mem, sizeof ref_mem), NULL);
    poison_scan(&s);
    poison_scan(&ref);
    make_grid(&test_file_lines, 4, 5, 0, 0, -1);
    assert_result(read_lines(&s, &test_file_lines, "\n", &d), FSP_E_BUFFER, &d);
    assert_string_equal(d.field, "size");
    expect_identical_bytes(&s, &ref);
    make_grid(&test_file_lines, 2, 8, 0, 0, -1); /* 16 samples: fits a 4 x 4 capacity */
    assert_ok(read_lines(&s, &test_file_lines, "\n", &d), &d);
    assert_int_equal(s.rows, 2);
    assert_int_equal(s.cols, 8);
    assert_near(s.xyz[15][0], sx(1, 7), 0.0);
}

static double wide_random(test_rng *rng)
{
    /* mantissas at full precision over many exponents, and some exact values */
    double v = test_rng_uniform(rng, -1.0, 1.0);
    switch (test_rng_next(rng) % 6) {
    case 0: return v * 1e-200;
    case 1: return v * 1e200;
    case 2: return (double)(int)(v * 100.0) / 4.0;
    case 3: return v == 0.0 ? -0.0 : v * 1e-5;
    default: return v * 3.0;
    }
}

static void fill_random_scan(fsp_scan *s, test_rng *rng, int rows, int cols, int color)
{
    int i;
    assert_ok(fsp_scan_reset(s, rows, cols), NULL);
    s->has_color = color;
    s->has_cylinder = (int)(test_rng_next(rng) & 1);
    if (s->has_cylinder)
        for (i = 0; i < 4; i++)
            s->cylinder[i] = wide_random(rng);
    for (i = 0; i < rows * cols; i++) {
        s->valid[i] = test_rng_next(rng) % 5 != 0;
        if (!s->valid[i])
            continue;
        s->xyz[i][0] = wide_random(rng);
        s->xyz[i][1] = wide_random(rng);
        s->xyz[i][2] = wide_random(rng);
        if (color) {
            s->rgb[i][0] = (float)test_rng_uniform(rng, 0.0, 1.0);
            s->rgb[i][1] = (float)test_rng_uniform(rng, 0.0, 1.0);
            s->rgb[i][2] = i % 7 ? (float)test_rng_uniform(rng, 0.0, 1.0) : 1.0f;
        }
    }
}

static void expect_same_scan(const fsp_scan *a, const fsp_scan *b)
{
    int i, n = a->rows * a->cols;
    assert_int_equal(a->rows, b->rows);
    assert_int_equal(a->cols, b->cols);
    assert_int_equal(a->has_color, b->has_color);
    assert_int_equal(a->has_cylinder, b->has_cylinder);
    assert_memory_equal(a->cylinder, b->cylinder, sizeof a->cylinder);
    for (i = 0; i < n; i++) {
        assert_int_equal(a->valid[i], b->valid[i]);
        if (!a->valid[i])
            continue;
        assert_memory_equal(a->xyz[i], b->xyz[i], sizeof a->xyz[i]);
        if (a->has_color)
            assert_memory_equal(a->rgb[i], b->rgb[i], sizeof a->rgb[i]);
    }
}

static void scan_write_then_read_gives_bit_identical_random_grids(void **state)
{
    test_rng rng = { 7 };
    int trial;
    (void)state;
    for (trial = 0; trial < 12; trial++) {
        tool_membuf out = { 0 };
        fsp_diag d;
        char *buf;
        int rows = 1 + (int)(test_rng_next(&rng) % 20), cols = 1 + (int)(test_rng_next(&rng) % 20);
        fill_random_scan(&scan_a, &rng, rows, cols, trial % 3 != 0);
        assert_ok(fsp_scan_write(&scan_a, tool_membuf_sink, &out), NULL);
        buf = test_exact_copy(out.data, out.len);
        poison_scan(&scan_b);
        assert_ok(fsp_scan_read(&scan_b, buf, out.len, &d), &d);
        expect_same_scan(&scan_a, &scan_b);
        free(buf);
        tool_membuf_free(&out);
    }
}

static void scan_write_gives_the_documented_text(void **state)
{
    tool_membuf out = { 0 };
    (void)state;
    assert_ok(fsp_scan_reset(&scan_a, 1, 2), NULL);
    scan_a.has_color = 1;
    scan_a.valid[0] = 1;
    scan_a.xyz[0][0] = 0.1;
    scan_a.xyz[0][1] = -2.0;
    scan_a.xyz[0][2] = 1.0 / 3.0;
    scan_a.rgb[0][0] = 0.5f;
    scan_a.rgb[0][1] = 0.0f;
    scan_a.rgb[0][2] = 1.0f;
    assert_ok(fsp_scan_write(&scan_a, tool_membuf_sink, &out), NULL);
    assert_string_equal(out.data, "facespline-grid 1\nsize 1 2\n"
                                  "0.1 -2 0.33333333333333331 0.5 0 1\nnan\n");
    tool_membuf_free(&out);
}

static int failing_sink(void *user, const char *data, size_t len)
{
    (void)user;
    (void)data;
    (void)len;
    return -1;
}

static void scan_write_reports_a_failing_sink_as_io(void **state)
{
    (void)state;
    assert_ok(fsp_scan_reset(&scan_a, 2, 2), NULL);
    assert_int_equal(fsp_scan_write(&scan_a, failing_sink, NULL), FSP_E_IO);
}

/* A 2 x 2 grid whose x is the column, y the row and z their product: bilinear
 * interpolation reproduces x and y exactly and z = row * col (bilinear in each). */
static void fill_bilinear_square(fsp_scan *s)
{
    int r, c;
    assert_ok(fsp_scan_reset(s, 2, 2), NULL);
    for (r = 0; r < 2; r++)
        for (c = 0; c < 2; c++) {
            s->valid[2 * r + c] = 1;
            s->xyz[2 * r + c][0] = c;
            s->xyz[2 * r + c][1] = r;
            s->xyz[2 * r + c][2] = r * c;
        }
}

static void scan_point_interpolates_bilinearly_between_four_valid_samples(void **state)
{
    fsp_real p[3];
    (void)state;
    fill_bilinear_square(&scan_a);
    assert_int_equal(fsp_scan_point(&scan_a, 0.25, 0.75, p), 1);
    assert_near(p[0], 0.75, 1e-15);
    assert_near(p[1], 0.25, 1e-15);
    assert_near(p[2], 0.25 * 0.75, 1e-15);
    assert_int_equal(fsp_scan_point(&scan_a, 1.0, 1.0, p), 1); /* the last sample itself */
    assert_near(p[2], 1.0, 1e-15);
}

static void scan_point_renormalises_over_the_valid_corners(void **state)
{
    fsp_real p[3];
    (void)state;
    fill_bilinear_square(&scan_a);
    scan_a.valid[3] = 0; /* (1, 1) missing: the point is the weighted mean of the other three */
    assert_int_equal(fsp_scan_point(&scan_a, 0.5, 0.5, p), 1);
    assert_near(p[0], 1.0 / 3.0, 1e-15);
    assert_near(p[1], 1.0 / 3.0, 1e-15);
    assert_near(p[2], 0.0, 1e-15);
}

static void scan_point_without_a_valid_corner_leaves_the_point_untouched(void **state)
{
    fsp_real p[3] = { 7, 8, 9 };
    (void)state;
    fill_bilinear_square(&scan_a);
    scan_a.valid[0] = 0;
    assert_int_equal(fsp_scan_point(&scan_a, 0.0, 0.0, p), 0); /* only (0, 0) has weight */
    assert_int_equal(fsp_scan_point(&scan_a, 5.0, 0.0, p), 0);
    assert_int_equal(fsp_scan_point(&scan_a, -3.0, 0.5, p), 0);
    assert_int_equal(fsp_scan_point(&scan_a, NAN, 0.5, p), 0);
    assert_true(p[0] == 7 && p[1] == 8 && p[2] == 9);
}

/* The span is the rms distance from the centroid: the 8 corners of a cube of half-side h
 * about any centre are each sqrt(3) h from it, at h = 1e-300 and 1e290 too (where the
 * squares leave the doubles' range); invalid points do not count; a point that is not
 * finite gives NaN, no point 0. */
static void points_span_is_the_rms_distance_from_the_centroid_at_any_scale(void **state)
{
    static const double h[] = { 1.0, 1e-300, 1e290 };
    fsp_real p[9][3];
    unsigned char valid[9];
    int i, k, q;
    (void)state;
    for (i = 0; i < 3; i++) {
        for (k = 0; k < 8; k++) {
            p[k][0] = 5 * h[i] + ((k & 1) ? h[i] : -h[i]);
            p[k][1] = -3 * h[i] + ((k & 2) ? h[i] : -h[i]);
            p[k][2] = 2 * h[i] + ((k & 4) ? h[i] : -h[i]);
            valid[k] = 1;
        }
        for (q = 0; q < 3; q++)
            p[8][q] = 1e6 * h[i]; /* far off, and not valid */
        valid[8] = 0;
        assert_near(fsp_points_span((const fsp_real(*)[3])p, valid, 9) / h[i], sqrt(3.0), 1e-12);
        assert_near(fsp_points_span((const fsp_real(*)[3])p, NULL, 8) / h[i], sqrt(3.0), 1e-12);
    }
    assert_near(fsp_points_span((const fsp_real(*)[3])p, valid, 0), 0, 0);
    p[3][1] = NAN;
    assert_true(isnan(fsp_points_span((const fsp_real(*)[3])p, valid, 9)));
}

/* ---- samples seen through an opening (fsp_scan_cut_cavity) ---- */

/* A face on a 60 x 80 grid, built in a local frame (X right, Y up, Z out of the face:
 * the depth) and carried into the scan's frame by a rotation and a scale, so that the
 * depth the function measures along `dir` is the local Z times the scale. The lips'
 * outline is a 12-gon on the ellipse of semi-axes 12 rows and 20 columns about
 * (30, 40); every sample lies on the plane Z = 0.05 (c - 40) + lip_z (the lips, a face
 * turned a little), and the samples strictly inside the ellipse of semi-axes 7 and 13
 * (well inside the 12-gon) are a pit: Z = the plane minus pit_depth. The 12-gon's points
 * lie on the plane too, so the rim's depth at every column is the plane's (linear along
 * each edge): a sample is behind the rim by exactly pit_depth - lip_z. */
#define CAV_ROWS 60
#define CAV_COLS 80
static const double cav_rot[3][3] = { { 0.8, 0.0, 0.6 }, { -0.36, 0.8, 0.48 }, { -0.48, -0.6, 0.64 } };

static int cav_in_pit(int r, int c)
{
    double a = (r - 30) / 7.0, b = (c - 40) / 13.0;
    return a * a + b * b < 1;
}

static double cav_plane(double col)
{
    return 0.05 * (col - 40);
}

/* The scan's point of local (X, Y, Z) at `scale`. */
static void cav_point(double out[3], double x, double y, double z, double scale)
{
    int k;
    for (k = 0; k < 3; k++)
        out[k] = scale * (cav_rot[k][0] * x + cav_rot[k][1] * y + cav_rot[k][2] * z);
}

static void cav_face(fsp_scan *s, double (*rim)[5], double scale, double lip_z, double pit_depth)
{
    int r, c, k;
    assert_ok(fsp_scan_reset(s, CAV_ROWS, CAV_COLS), NULL);
    for (r = 0; r < CAV_ROWS; r++)
        for (c = 0; c < CAV_COLS; c++) {
            double z = cav_plane(c) + lip_z - (cav_in_pit(r, c) ? pit_depth : 0);
            cav_point(s->xyz[r * CAV_COLS + c], 0.5 * c, -0.5 * r, z, scale);
            s->valid[r * CAV_COLS + c] = 1;
        }
    for (k = 0; k < 12; k++) {
        double t = 2 * 3.14159265358979 * k / 12, row = 30 + 12 * sin(t), col = 40 + 20 * cos(t);
        rim[k][0] = row;
        rim[k][1] = col;
        cav_point(&rim[k][2], 0.5 * col, -0.5 * row, cav_plane(col), scale);
    }
}

/* The scan's out-of-the-face direction at length 3 (any length but zero will do). */
static void cav_dir(double dir[3])
{
    int k;
    for (k = 0; k < 3; k++)
        dir[k] = 3 * cav_rot[k][2];
}

/* An open mouth: the pit 1.0 behind the rim (local units) with behind = 0.3 is dropped,
 * sample for sample, and nothing else is, at the scales 1e-3, 1 and 1e4 (the direction's
 * length 1, 1e200, 1e-200); a pit sample already missing stays missing and is not counted. */
static void cut_cavity_drops_exactly_the_samples_behind_the_lips(void **state)
{
    static const double scales[] = { 1e-3, 1.0, 1e4 };
    /* dir of any length: its squares would overflow at 1e200 and underflow at 1e-200 */
    static const double lengths[] = { 1.0, 1e200, 1e-200 };
    double rim[12][5], dir[3];
    int i, k, r, c, dropped, want = 0;
    (void)state;
    for (r = 0; r < CAV_ROWS; r++)
        for (c = 0; c < CAV_COLS; c++)
            want += cav_in_pit(r, c);
    want -= 1; /* (30, 40), the pit's centre, is made missing below */
    assert_true(want > 200);
    for (i = 0; i < 3; i++) {
        cav_dir(dir);
        for (k = 0; k < 3; k++)
            dir[k] *= lengths[i];
        cav_face(&scan_a, rim, scales[i], 0.0, 1.0);
        scan_a.valid[30 * CAV_COLS + 40] = 0;
        dropped = -77;
        assert_ok(fsp_scan_cut_cavity(&scan_a, &dropped, (const fsp_real(*)[5])rim, 12, dir,
                                      0.3 * scales[i]), NULL);
        assert_int_equal(dropped, want);
        for (r = 0; r < CAV_ROWS; r++)
            for (c = 0; c < CAV_COLS; c++)
                if (scan_a.valid[r * CAV_COLS + c] != !cav_in_pit(r, c))
                    fail_msg("scale %g: sample (%d, %d) valid %d, in the pit %d", scales[i], r, c,
                             scan_a.valid[r * CAV_COLS + c], cav_in_pit(r, c));
    }
}

/* The depth rule on its own: the pit 0.29 behind the rim is kept with behind = 0.3, and
 * 0.31 behind it is dropped (the rim's depth is the plane's at every column: the turned
 * face's corners lie deeper than its middle); a sample deep behind the face but outside
 * the lips' outline (the region beyond the rim, here the pit moved off it) is kept. */
static void cut_cavity_measures_depth_against_the_rim_at_the_samples_column(void **state)
{
    double rim[12][5], dir[3];
    int dropped, r, c, n;
    (void)state;
    cav_dir(dir);
    cav_face(&scan_a, rim, 2.0, 0.0, 0.29);
    assert_ok(fsp_scan_cut_cavity(&scan_a, &dropped, (const fsp_real(*)[5])rim, 12, dir, 0.3 * 2.0), NULL);
    assert_int_equal(dropped, 0);
    cav_face(&scan_a, rim, 2.0, 0.0, 0.31);
    assert_ok(fsp_scan_cut_cavity(&scan_a, &dropped, (const fsp_real(*)[5])rim, 12, dir, 0.3 * 2.0), NULL);
    assert_true(dropped > 200);
    /* every sample 5 behind the face; the rim 30 columns to the right, half off the grid */
    cav_face(&scan_a, rim, 1.0, -5.0, 0.0);
    for (n = 0; n < 12; n++) {
        rim[n][1] += 30;
        cav_point(&rim[n][2], 0.5 * rim[n][1], -0.5 * rim[n][0], cav_plane(rim[n][1]), 1.0);
    }
    /* the samples inside the moved outline are dropped (all lie 5 behind), none outside */
    assert_ok(fsp_scan_cut_cavity(&scan_a, &dropped, (const fsp_real(*)[5])rim, 12, dir, 0.3), NULL);
    n = 0;
    for (r = 0; r < CAV_ROWS; r++)
        for (c = 0; c < 50; c++)
            n += !scan_a.valid[r * CAV_COLS + c];
    assert_int_equal(n, 0); /* left of the outline's leftmost column (50): every sample kept */
    assert_true(dropped > 200);
}

/* The deeper lip decides: an open jaw's lower lip lies behind the upper one, and its own
 * inner side, seen between them, is kept. The rim's lower half (and its corners) lies 1
 * behind its upper half; every sample inside lies at the lower lip's depth, 1.29 or
 * 1.31 behind the upper lip: with behind = 0.3 the first are kept, the second dropped. */
static void cut_cavity_measures_depth_against_the_deeper_lip(void **state)
{
    double rim[12][5], dir[3];
    int dropped, k, r, c, inside = 0;
    (void)state;
    cav_dir(dir);
    for (k = 0; k < 2; k++) {
        cav_face(&scan_a, rim, 1.0, 0.0, 0.0);
        for (r = 0; r < CAV_ROWS; r++)
            for (c = 0; c < CAV_COLS; c++)
                if (cav_in_pit(r, c))
                    cav_point(scan_a.xyz[r * CAV_COLS + c], 0.5 * c, -0.5 * r,
                              cav_plane(c) - (k ? 1.31 : 1.29), 1.0);
        for (r = 0; r < 12; r++)
            if (rim[r][0] >= 30 - 1e-9)
                cav_point(&rim[r][2], 0.5 * rim[r][1], -0.5 * rim[r][0], cav_plane(rim[r][1]) - 1, 1.0);
        assert_ok(fsp_scan_cut_cavity(&scan_a, &dropped, (const fsp_real(*)[5])rim, 12, dir, 0.3), NULL);
        if (k == 0) {
            assert_int_equal(dropped, 0);
        } else {
            for (r = 0; r < CAV_ROWS; r++)
                for (c = 0; c < CAV_COLS; c++)
                    inside += cav_in_pit(r, c);
            assert_int_equal(dropped, inside);
        }
    }
}

/* Inside by the even-odd rule: a rim that a column crosses four times (a C open to the
 * subject's left: rows 10-20 and 30-40 inside between columns 20 and 50, the notch
 * between them outside), every sample 5 behind it: the samples of the two bars are
 * dropped, the notch's and those beyond the rim kept. */
static void cut_cavity_keeps_the_notch_of_a_rim_that_is_not_convex(void **state)
{
    static const double rc[8][2] = { { 10, 10 }, { 10, 50 }, { 20, 50 }, { 20, 20 },
                                     { 30, 20 }, { 30, 50 }, { 40, 50 }, { 40, 10 } };
    double rim[12][5], dir[3];
    int dropped, k, r, c, want = 0;
    (void)state;
    cav_dir(dir);
    cav_face(&scan_a, rim, 1.0, -5.0, 0.0);
    for (k = 0; k < 8; k++) {
        rim[k][0] = rc[k][0] + 0.5; /* off the rows: no sample on a horizontal edge */
        rim[k][1] = rc[k][1] + 0.5;
        cav_point(&rim[k][2], 0.5 * rim[k][1], -0.5 * rim[k][0], cav_plane(rim[k][1]), 1.0);
    }
    assert_ok(fsp_scan_cut_cavity(&scan_a, &dropped, (const fsp_real(*)[5])rim, 8, dir, 0.3), NULL);
    for (r = 0; r < CAV_ROWS; r++)
        for (c = 0; c < CAV_COLS; c++) {
            int bar = (r >= 11 && r <= 20 && c >= 11 && c <= 50) || (r >= 31 && r <= 40 && c >= 11 && c <= 50) ||
                      (r >= 11 && r <= 40 && c >= 11 && c <= 20);
            want += bar;
            if (scan_a.valid[r * CAV_COLS + c] != !bar)
                fail_msg("sample (%d, %d) valid %d, inside %d", r, c, scan_a.valid[r * CAV_COLS + c], bar);
        }
    assert_int_equal(dropped, want);
}

/* The rim's depth at a sample is that of the crossings of its column nearest above and
 * below it, not of the column's first and last: the C of the case above with its bottom
 * edge (row 40.5) 2 behind the rest, every sample 0.5 behind the rest. The upper bar's
 * columns 21-50 are crossed four times; their upper bar (rows 11-20) lies between
 * crossings at the rim's own depth, 0.5 behind them: dropped. Their lower bar lies above
 * the deep edge, and columns 11-20, crossed only at rows 10.5 and 40.5, reach it too: the
 * deeper crossing decides, they lie in front of it: kept. */
static void cut_cavity_takes_the_crossings_nearest_the_sample(void **state)
{
    static const double rc[8][2] = { { 10, 10 }, { 10, 50 }, { 20, 50 }, { 20, 20 },
                                     { 30, 20 }, { 30, 50 }, { 40, 50 }, { 40, 10 } };
    double rim[12][5], dir[3];
    int dropped, k, r, c;
    (void)state;
    cav_dir(dir);
    cav_face(&scan_a, rim, 1.0, -0.5, 0.0);
    for (k = 0; k < 8; k++) {
        rim[k][0] = rc[k][0] + 0.5;
        rim[k][1] = rc[k][1] + 0.5;
        cav_point(&rim[k][2], 0.5 * rim[k][1], -0.5 * rim[k][0], cav_plane(rim[k][1]) - (k >= 6 ? 2 : 0), 1.0);
    }
    assert_ok(fsp_scan_cut_cavity(&scan_a, &dropped, (const fsp_real(*)[5])rim, 8, dir, 0.3), NULL);
    for (r = 0; r < CAV_ROWS; r++)
        for (c = 0; c < CAV_COLS; c++) {
            int gone = r >= 11 && r <= 20 && c >= 21 && c <= 50;
            if (scan_a.valid[r * CAV_COLS + c] != !gone)
                fail_msg("sample (%d, %d) valid %d, dropped %d", r, c, scan_a.valid[r * CAV_COLS + c], gone);
        }
    assert_int_equal(dropped, 10 * 30);
}

/* A closed mouth: the lips' outline as a closed mouth gives it (the upper and lower lip
 * 1.5 rows apart at the middle), the lips bulging up to 0.4 in front of the rim and their
 * line of contact a groove 0.05 behind it: nothing is dropped, every flag as it was. */
static void cut_cavity_drops_nothing_from_a_closed_mouth(void **state)
{
    double rim[12][5], dir[3];
    int dropped = -77, r, c, k;
    (void)state;
    cav_dir(dir);
    cav_face(&scan_a, rim, 1.0, 0.0, 0.0);
    for (k = 0; k < 12; k++) {
        double t = 2 * 3.14159265358979 * k / 12, row = 30 + 1.5 * sin(t), col = 40 + 20 * cos(t);
        rim[k][0] = row;
        rim[k][1] = col;
        cav_point(&rim[k][2], 0.5 * col, -0.5 * row, cav_plane(col), 1.0);
    }
    for (r = 27; r <= 33; r++)
        for (c = 20; c <= 60; c++) {
            double bulge = r == 30 ? -0.05 : 0.4 * (1 - abs(c - 40) / 20.0);
            cav_point(scan_a.xyz[r * CAV_COLS + c], 0.5 * c, -0.5 * r, cav_plane(c) + bulge, 1.0);
        }
    memcpy(scan_b.valid, scan_a.valid, CAV_ROWS * CAV_COLS);
    assert_ok(fsp_scan_cut_cavity(&scan_a, &dropped, (const fsp_real(*)[5])rim, 12, dir, 0.3), NULL);
    assert_int_equal(dropped, 0);
    assert_memory_equal(scan_a.valid, scan_b.valid, CAV_ROWS * CAV_COLS);
}

/* Rims of 2 or 65 points, a rim value or a direction that is not finite, a rim row or
 * column 2e6 off the grid, a zero direction, a negative or NaN `behind`: FSP_E_RANGE, the
 * flags and *dropped as they were. */
static void cut_cavity_rejects_bad_rims_leaving_the_scan(void **state)
{
    static double rim[FSP_CAVITY_RIM_MAX + 1][5];
    double dir[3], zero[3] = { 0, 0, 0 }, nan3[3] = { 0, NAN, 1 };
    int dropped = -77, k;
    (void)state;
    cav_dir(dir);
    cav_face(&scan_a, rim, 1.0, 0.0, 1.0);
    for (k = 12; k <= FSP_CAVITY_RIM_MAX; k++)
        memcpy(rim[k], rim[k % 12], sizeof rim[k]);
    memcpy(scan_b.valid, scan_a.valid, CAV_ROWS * CAV_COLS);
#define BAD(call) do { assert_int_equal((call), FSP_E_RANGE); assert_int_equal(dropped, -77); \
                       assert_memory_equal(scan_a.valid, scan_b.valid, CAV_ROWS * CAV_COLS); } while (0)
    BAD(fsp_scan_cut_cavity(&scan_a, &dropped, (const fsp_real(*)[5])rim, 2, dir, 0.3));
    BAD(fsp_scan_cut_cavity(&scan_a, &dropped, (const fsp_real(*)[5])rim, FSP_CAVITY_RIM_MAX + 1, dir, 0.3));
    BAD(fsp_scan_cut_cavity(&scan_a, &dropped, (const fsp_real(*)[5])rim, 12, zero, 0.3));
    BAD(fsp_scan_cut_cavity(&scan_a, &dropped, (const fsp_real(*)[5])rim, 12, nan3, 0.3));
    BAD(fsp_scan_cut_cavity(&scan_a, &dropped, (const fsp_real(*)[5])rim, 12, dir, -0.1));
    BAD(fsp_scan_cut_cavity(&scan_a, &dropped, (const fsp_real(*)[5])rim, 12, dir, NAN));
    for (k = 0; k < 5; k++) {
        double keep = rim[7][k];
        rim[7][k] = k % 2 ? INFINITY : NAN;
        BAD(fsp_scan_cut_cavity(&scan_a, &dropped, (const fsp_real(*)[5])rim, 12, dir, 0.3));
        rim[7][k] = k == 0 ? 2e6 : -2e6; /* finite, but far off any grid */
        if (k < 2)
            BAD(fsp_scan_cut_cavity(&scan_a, &dropped, (const fsp_real(*)[5])rim, 12, dir, 0.3));
        rim[7][k] = keep;
    }
#undef BAD
    /* the same rim well formed: the pit goes (the table above left it only for its inputs) */
    assert_ok(fsp_scan_cut_cavity(&scan_a, &dropped, (const fsp_real(*)[5])rim, FSP_CAVITY_RIM_MAX, dir, 0.3),
              NULL);
    assert_true(dropped > 200);
}

/* A rim that runs off the grid on every side the grid has: a rectangle (so what lies
 * inside is known without the even-odd rule) whose corners lie off the rows above and
 * below and off the columns to the left, every sample 5 behind it. Exactly the samples of
 * the grid's columns 0 .. 10 are dropped, every row of them; the flags past the grid's
 * last sample (the memory a row or column past the grid would reach) are untouched; and
 * the count may go to NULL. Then a rectangle round the whole grid drops every sample. */
static void cut_cavity_clips_a_rim_that_runs_off_the_grid(void **state)
{
    static const double boxes[2][4] = { { -10.5, 70.5, -20.5, 10.5 },    /* rows, cols */
                                        { -1e5, 1e5, -3.5, 1e5 } };
    double rim[12][5], dir[3];
    int b, k, r, c, dropped, beyond = 3 * CAV_COLS;
    (void)state;
    cav_dir(dir);
    for (b = 0; b < 2; b++) {
        cav_face(&scan_a, rim, 1.0, -5.0, 0.0);
        /* the samples a row past the grid would be: valid, as deep as the grid's */
        for (k = 0; k < beyond; k++) {
            int i = CAV_ROWS * CAV_COLS + k;
            cav_point(scan_a.xyz[i], 0.5 * (k % CAV_COLS), -0.5 * (CAV_ROWS + k / CAV_COLS), -5.0, 1.0);
            scan_a.valid[i] = 1;
        }
        for (k = 0; k < 4; k++) {
            rim[k][0] = boxes[b][k == 0 || k == 1 ? 0 : 1];
            rim[k][1] = boxes[b][k == 0 || k == 3 ? 2 : 3];
            cav_point(&rim[k][2], 0.5 * rim[k][1], -0.5 * rim[k][0], cav_plane(rim[k][1]), 1.0);
        }
        dropped = -77;
        assert_ok(fsp_scan_cut_cavity(&scan_a, b ? NULL : &dropped, (const fsp_real(*)[5])rim, 4, dir, 0.3),
                  NULL);
        for (r = 0; r < CAV_ROWS; r++)
            for (c = 0; c < CAV_COLS; c++) {
                int inside = b || c <= 10;
                if (scan_a.valid[r * CAV_COLS + c] != !inside)
                    fail_msg("box %d: sample (%d, %d) valid %d, inside %d", b, r, c, scan_a.valid[r * CAV_COLS + c],
                             inside);
            }
        if (!b)
            assert_int_equal(dropped, CAV_ROWS * 11);
        for (k = 0; k < beyond; k++)
            if (!scan_a.valid[CAV_ROWS * CAV_COLS + k])
                fail_msg("box %d: the flag %d past the grid's last sample was cleared", b, k);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(scan_read_gives_the_samples_colours_and_cylinder_of_a_small_grid),
        cmocka_unit_test(scan_read_accepts_a_grid_without_colour_or_cylinder),
        cmocka_unit_test(scan_read_accepts_comments_blank_lines_and_cylinder_before_size),
        cmocka_unit_test(scan_read_gives_identical_results_for_crlf_and_lf),
        cmocka_unit_test(scan_read_never_reads_past_an_unterminated_buffer),
        cmocka_unit_test(scan_read_accepts_the_largest_grid_and_rejects_one_more_row),
        cmocka_unit_test(scan_read_rejects_each_row_of_the_bad_input_table_with_its_code_and_line),
        cmocka_unit_test(scan_read_rejects_a_wrong_version_on_line_1),
        cmocka_unit_test(scan_read_reports_the_line_of_a_bad_sample_counting_comments),
        cmocka_unit_test(scan_read_rejects_every_truncation_at_a_line_end),
        cmocka_unit_test(scan_init_gives_an_empty_grid_in_memory_sized_by_the_grid),
        cmocka_unit_test(scan_bytes_is_what_the_samples_hold),
        cmocka_unit_test(scan_init_rejects_bad_sizes_and_short_memory_leaving_the_scan),
        cmocka_unit_test(scan_reset_reshapes_within_the_capacity_only),
        cmocka_unit_test(scan_copy_copies_the_samples_not_the_pointers),
        cmocka_unit_test(scan_read_size_gives_the_header_size_before_any_memory),
        cmocka_unit_test(scan_read_rejects_a_grid_larger_than_the_memory_leaving_the_scan),
        cmocka_unit_test(scan_write_then_read_gives_bit_identical_random_grids),
        cmocka_unit_test(scan_write_gives_the_documented_text),
        cmocka_unit_test(scan_write_reports_a_failing_sink_as_io),
        cmocka_unit_test(scan_point_interpolates_bilinearly_between_four_valid_samples),
        cmocka_unit_test(scan_point_renormalises_over_the_valid_corners),
        cmocka_unit_test(scan_point_without_a_valid_corner_leaves_the_point_untouched),
        cmocka_unit_test(points_span_is_the_rms_distance_from_the_centroid_at_any_scale),
        cmocka_unit_test(cut_cavity_drops_exactly_the_samples_behind_the_lips),
        cmocka_unit_test(cut_cavity_measures_depth_against_the_rim_at_the_samples_column),
        cmocka_unit_test(cut_cavity_measures_depth_against_the_deeper_lip),
        cmocka_unit_test(cut_cavity_keeps_the_notch_of_a_rim_that_is_not_convex),
        cmocka_unit_test(cut_cavity_takes_the_crossings_nearest_the_sample),
        cmocka_unit_test(cut_cavity_drops_nothing_from_a_closed_mouth),
        cmocka_unit_test(cut_cavity_rejects_bad_rims_leaving_the_scan),
        cmocka_unit_test(cut_cavity_clips_a_rim_that_runs_off_the_grid),
    };
    test_scan_alloc(&scan_a, FSP_SCAN_MAX_ROWS, FSP_SCAN_MAX_COLS);
    test_scan_alloc(&scan_b, FSP_SCAN_MAX_ROWS, FSP_SCAN_MAX_COLS);
    test_scan_alloc(&scan_ref, FSP_SCAN_MAX_ROWS, FSP_SCAN_MAX_COLS);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
