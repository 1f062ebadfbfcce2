/* tests/test_facs.c — AU tables: format, default table, blending, posing invariants. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

/* A mirror-symmetric face-like mask with no AU in it: control points on a half cylinder of
 * radius 1.2 around the y axis (columns at angles symmetric about the front, rows evenly
 * down), bulged forward in the middle so that it is not planar. */
static void cylinder_mask(fsp_mask *m)
{
    int r, c;
    fsp_mask_init(m);
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++) {
            double th = (c - 7.5) * 0.2, y = (6.0 - r) * 0.25;
            double rad = 1.2 + 0.1 * cos(th) * exp(-y * y);
            m->cp[r][c][0] = rad * sin(th);
            m->cp[r][c][1] = y;
            m->cp[r][c][2] = rad * cos(th);
            m->cp[r][c][3] = c / 15.0;
            m->cp[r][c][4] = 1.0 - r / 12.0;
        }
    fsp_mask_default_trims(m);
}

static fsp_au_table *default_table(void)
{
    static fsp_au_table t;
    static int loaded;
    if (!loaded) {
        assert_ok(fsp_au_table_default(&t), NULL);
        loaded = 1;
    }
    return &t;
}

static fsp_au_weights weights_of(const fsp_au_table *t, const char *spec)
{
    fsp_au_weights w;
    fsp_diag d;
    fsp_au_weights_clear(&w);
    assert_ok(fsp_au_weights_parse(&w, t, spec, strlen(spec), &d), &d);
    return w;
}

static void posed_by(fsp_mask *out, const fsp_mask *m, const fsp_au_table *t, const char *spec)
{
    fsp_au_weights w = weights_of(t, spec);
    assert_ok(fsp_facs_pose(out, m, t, &w), NULL);
}

/* ---- the default table ---- */

static void default_table_text_equals_the_installed_file(void **state)
{
    size_t len, flen;
    const char *text = fsp_au_default_text(&len);
    char *file = test_read_file("data/share/default.fau", &flen);
    (void)state;
    if (!file)
        skip(); /* not run from the source tree */
    assert_int_equal(len, flen);
    assert_memory_equal(text, file, len);
    free(file);
}

static void default_table_defines_the_required_aus(void **state)
{
    static const char *const ids[] = { "1", "2", "4", "5", "6", "7", "9", "10", "12", "15",
                                       "17", "20", "23", "25", "26", "45" };
    const fsp_au_table *t = default_table();
    size_t i;
    (void)state;
    for (i = 0; i < sizeof ids / sizeof ids[0]; i++) {
        fsp_au_weights w;
        int a, moved = 0;
        fsp_au_weights_clear(&w);
        assert_ok(fsp_au_weights_add(&w, t, ids[i], 1.0), NULL);
        for (a = 0; a < t->nau; a++)
            if (w.w[a] != 0.0)
                moved += t->au[a].ncp;
        if (moved == 0)
            fail_msg("AU %s moves no control point", ids[i]);
    }
    /* the unilateral ones of the issue */
    assert_true(fsp_au_find(t, "12L") >= 0 && fsp_au_find(t, "12R") >= 0);
    assert_int_equal(fsp_au_find(t, "12"), -1);
}

/* The prototypes, written out independently of the table. */
static void default_expressions_use_the_prototype_aus(void **state)
{
    static const struct { const char *name, *aus; } want[] = {
        { "happiness", "6,12" },
        { "sadness", "1,4,15" },
        { "anger", "4,5,7,23" },
        { "surprise", "1,2,5,26" },
        { "fear", "1,2,4,5,20,26" },
        { "disgust", "9,15" },
    };
    const fsp_au_table *t = default_table();
    size_t i;
    int a;
    (void)state;
    for (i = 0; i < sizeof want / sizeof want[0]; i++) {
        fsp_au_weights got, exp = weights_of(t, want[i].aus);
        fsp_au_weights_clear(&got);
        assert_ok(fsp_au_weights_add_expr(&got, t, want[i].name, 1.0), NULL);
        for (a = 0; a < FSP_AU_MAX; a++)
            assert_near(got.w[a], exp.w[a], 0);
    }
    assert_true(fsp_expr_find(t, "neutral") >= 0);
    assert_true(fsp_expr_find(t, "friendly") >= 0);
    assert_true(fsp_expr_find(t, "angry") >= 0);
    assert_true(fsp_expr_find(t, "sad") >= 0);
    assert_int_equal(t->expr[fsp_expr_find(t, "neutral")].nuse, 0);
}

/* ---- posing ---- */

static void intensity_zero_is_the_neutral_mask_bit_for_bit(void **state)
{
    fsp_mask m, p;
    fsp_au_weights w;
    const fsp_au_table *t = default_table();
    (void)state;
    cylinder_mask(&m);
    test_poison(&p, sizeof p);
    fsp_au_weights_clear(&w);
    assert_ok(fsp_facs_pose(&p, &m, t, &w), NULL);
    assert_memory_equal(&p, &m, sizeof m);
    posed_by(&p, &m, t, "12=0,1=0,26=0");
    assert_memory_equal(&p, &m, sizeof m);
}

static void rotate(double R[3][3], double s, const double tr[3], fsp_mask *m)
{
    int r, c, k;
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++) {
            double p[3], *q = m->cp[r][c];
            for (k = 0; k < 3; k++)
                p[k] = s * (R[k][0] * q[0] + R[k][1] * q[1] + R[k][2] * q[2]) + tr[k];
            memcpy(q, p, sizeof p);
        }
}

static void random_rotation(test_rng *rng, double R[3][3])
{
    double q[4], n = 0;
    int i;
    for (i = 0; i < 4; i++) {
        q[i] = test_rng_normal(rng);
        n += q[i] * q[i];
    }
    n = sqrt(n);
    for (i = 0; i < 4; i++)
        q[i] /= n;
    R[0][0] = 1 - 2 * (q[2] * q[2] + q[3] * q[3]);
    R[0][1] = 2 * (q[1] * q[2] - q[0] * q[3]);
    R[0][2] = 2 * (q[1] * q[3] + q[0] * q[2]);
    R[1][0] = 2 * (q[1] * q[2] + q[0] * q[3]);
    R[1][1] = 1 - 2 * (q[1] * q[1] + q[3] * q[3]);
    R[1][2] = 2 * (q[2] * q[3] - q[0] * q[1]);
    R[2][0] = 2 * (q[1] * q[3] - q[0] * q[2]);
    R[2][1] = 2 * (q[2] * q[3] + q[0] * q[1]);
    R[2][2] = 1 - 2 * (q[1] * q[1] + q[2] * q[2]);
}

static void pose_commutes_with_rotation_and_scale(void **state)
{
    test_rng rng = { 42 };
    const fsp_au_table *t = default_table();
    fsp_au_weights w = weights_of(t, "12L=0.8,1=0.5,26=0.3,45R=1,4=-0.2");
    int trial, r, c, k;
    (void)state;
    for (trial = 0; trial < 20; trial++) {
        fsp_mask m, a, b;
        double R[3][3], s = exp(test_rng_uniform(&rng, -3, 3)), tr[3];
        for (k = 0; k < 3; k++)
            tr[k] = test_rng_uniform(&rng, -10, 10);
        random_rotation(&rng, R);
        cylinder_mask(&m);
        /* rotate and scale, then pose */
        a = m;
        rotate(R, s, tr, &a);
        assert_ok(fsp_facs_pose(&a, &a, t, &w), NULL);
        /* pose, then rotate and scale */
        assert_ok(fsp_facs_pose(&b, &m, t, &w), NULL);
        rotate(R, s, tr, &b);
        for (r = 0; r < FSP_MASK_ROWS; r++)
            for (c = 0; c < FSP_MASK_COLS; c++)
                for (k = 0; k < 3; k++)
                    assert_near(a.cp[r][c][k], b.cp[r][c][k], 1e-12 * (s + 10));
    }
}

static void bilateral_au_equals_left_plus_right(void **state)
{
    static const char *const bi[] = { "2", "4", "5", "6", "7", "9", "10", "12", "15", "20", "45" };
    const fsp_au_table *t = default_table();
    fsp_mask m;
    size_t i;
    (void)state;
    cylinder_mask(&m);
    for (i = 0; i < sizeof bi / sizeof bi[0]; i++) {
        fsp_real both[FSP_MASK_ROWS][FSP_MASK_COLS][3], l[FSP_MASK_ROWS][FSP_MASK_COLS][3],
            rr[FSP_MASK_ROWS][FSP_MASK_COLS][3];
        char spec[32];
        fsp_au_weights w;
        int r, c, k;
        snprintf(spec, sizeof spec, "%s=0.7", bi[i]);
        w = weights_of(t, spec);
        assert_ok(fsp_facs_displacement(both, &m, t, &w), NULL);
        snprintf(spec, sizeof spec, "%sL=0.7", bi[i]);
        w = weights_of(t, spec);
        assert_ok(fsp_facs_displacement(l, &m, t, &w), NULL);
        snprintf(spec, sizeof spec, "%sR=0.7", bi[i]);
        w = weights_of(t, spec);
        assert_ok(fsp_facs_displacement(rr, &m, t, &w), NULL);
        for (r = 0; r < FSP_MASK_ROWS; r++)
            for (c = 0; c < FSP_MASK_COLS; c++)
                for (k = 0; k < 3; k++)
                    assert_near(both[r][c][k], l[r][c][k] + rr[r][c][k], 1e-15);
    }
}

static void symmetric_mask_posed_with_a_bilateral_au_stays_symmetric(void **state)
{
    static const char *const bi[] = { "1", "2", "4", "5", "6", "7", "9", "10", "12", "15",
                                      "17", "20", "23", "25", "26", "45" };
    const fsp_au_table *t = default_table();
    fsp_mask m, p;
    size_t i;
    int r, c;
    (void)state;
    cylinder_mask(&m);
    for (i = 0; i < sizeof bi / sizeof bi[0]; i++) {
        char spec[32];
        snprintf(spec, sizeof spec, "%s=1", bi[i]);
        posed_by(&p, &m, t, spec);
        for (r = 0; r < FSP_MASK_ROWS; r++)
            for (c = 0; c < FSP_MASK_COLS / 2; c++) {
                const double *a = p.cp[r][c], *b = p.cp[r][FSP_MASK_COLS - 1 - c];
                assert_near(a[0], -b[0], 1e-12);
                assert_near(a[1], b[1], 1e-12);
                assert_near(a[2], b[2], 1e-12);
            }
    }
}

/* Rows that must stay where they are: brow AUs nothing below the eye row (5), AU12 nothing
 * above the nose row (7). */
static void assert_rows_fixed(const fsp_mask *m, const char *spec, int from, int to)
{
    fsp_mask p;
    int r, c, k;
    posed_by(&p, m, default_table(), spec);
    for (r = from; r <= to; r++)
        for (c = 0; c < FSP_MASK_COLS; c++)
            for (k = 0; k < 3; k++)
                if (p.cp[r][c][k] != m->cp[r][c][k])
                    fail_msg("%s moves control point row %d col %d", spec, r, c);
}

static int moves_something(const fsp_mask *m, const char *spec)
{
    fsp_mask p;
    posed_by(&p, m, default_table(), spec);
    return memcmp(&p, m, sizeof p) != 0;
}

static void brow_aus_move_nothing_below_the_eye_row(void **state)
{
    fsp_mask m;
    (void)state;
    cylinder_mask(&m);
    assert_rows_fixed(&m, "1=1", 6, FSP_MASK_ROWS - 1);
    assert_rows_fixed(&m, "2=1", 6, FSP_MASK_ROWS - 1);
    assert_rows_fixed(&m, "4=1", 6, FSP_MASK_ROWS - 1);
    assert_true(moves_something(&m, "1=1") && moves_something(&m, "2=1") &&
                moves_something(&m, "4=1"));
}

static void lip_corner_puller_moves_nothing_above_the_nose_row(void **state)
{
    fsp_mask m;
    (void)state;
    cylinder_mask(&m);
    assert_rows_fixed(&m, "12=1", 0, 6);
    assert_rows_fixed(&m, "15=1", 0, 6);
    assert_true(moves_something(&m, "12=1"));
}

static void unilateral_aus_move_only_their_side(void **state)
{
    const fsp_au_table *t = default_table();
    fsp_mask m, p;
    int a, r, c;
    (void)state;
    cylinder_mask(&m);
    for (a = 0; a < t->nau; a++) {
        size_t n = strlen(t->au[a].id);
        char side = t->au[a].id[n - 1], spec[16];
        if (side != 'L' && side != 'R')
            continue;
        snprintf(spec, sizeof spec, "%s=1", t->au[a].id);
        posed_by(&p, &m, t, spec);
        for (r = 0; r < FSP_MASK_ROWS; r++)
            for (c = 0; c < FSP_MASK_COLS; c++) {
                int other = side == 'L' ? c < 8 : c >= 8;
                if (other && memcmp(p.cp[r][c], m.cp[r][c], sizeof m.cp[r][c]) != 0)
                    fail_msg("AU %s moves row %d col %d on the other side", t->au[a].id, r, c);
            }
    }
}

/* The lip corner puller raises the mouth corners (frame y), the brow lowerer lowers the
 * brows, the jaw drop lowers the chin: the signs a face must show. */
static void aus_move_the_face_the_way_their_names_say(void **state)
{
    const fsp_au_table *t = default_table();
    fsp_mask m, p;
    (void)state;
    cylinder_mask(&m);
    posed_by(&p, &m, t, "12=1");
    assert_true(p.cp[8][9][1] > m.cp[8][9][1] && p.cp[8][6][1] > m.cp[8][6][1]);
    posed_by(&p, &m, t, "4=1");
    assert_true(p.cp[4][8][1] < m.cp[4][8][1]);
    posed_by(&p, &m, t, "1=1");
    assert_true(p.cp[4][7][1] > m.cp[4][7][1]);
    posed_by(&p, &m, t, "26=1");
    assert_true(p.cp[11][7][1] < m.cp[11][7][1] - 0.05);
}

static void blending_is_linear_in_intensity(void **state)
{
    const fsp_au_table *t = default_table();
    fsp_mask m;
    fsp_real a[FSP_MASK_ROWS][FSP_MASK_COLS][3], b[FSP_MASK_ROWS][FSP_MASK_COLS][3],
        c2[FSP_MASK_ROWS][FSP_MASK_COLS][3];
    fsp_au_weights w1 = weights_of(t, "12=0.3"), w2 = weights_of(t, "1=0.9"),
                   w12 = weights_of(t, "12=0.6,1=1.8");
    int r, c, k;
    (void)state;
    cylinder_mask(&m);
    assert_ok(fsp_facs_displacement(a, &m, t, &w1), NULL);
    assert_ok(fsp_facs_displacement(b, &m, t, &w2), NULL);
    assert_ok(fsp_facs_displacement(c2, &m, t, &w12), NULL);
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++)
            for (k = 0; k < 3; k++)
                assert_near(c2[r][c][k], 2 * (a[r][c][k] + b[r][c][k]), 1e-14);
}

static void degenerate_frame_is_an_error_and_leaves_the_output(void **state)
{
    const fsp_au_table *t = default_table();
    fsp_mask m, p, before;
    fsp_au_weights w = weights_of(t, "12=1");
    (void)state;
    fsp_mask_init(&m);
    test_poison(&p, sizeof p);
    before = p;
    assert_result(fsp_facs_pose(&p, &m, t, &w), FSP_E_DEGENERATE, NULL);
    assert_memory_equal(&p, &before, sizeof p);
    cylinder_mask(&m);
    w.w[0] = NAN;
    assert_result(fsp_facs_pose(&p, &m, t, &w), FSP_E_NOT_FINITE, NULL);
    assert_memory_equal(&p, &before, sizeof p);
}

/* ---- format ---- */

static void table_round_trips_through_write_and_read(void **state)
{
    static fsp_au_table back;
    const fsp_au_table *t = default_table();
    test_buf buf = { 0 };
    fsp_diag d;
    int a, j;
    (void)state;
    assert_ok(fsp_au_table_write(t, test_buf_sink, &buf), NULL);
    test_poison(&back, sizeof back);
    assert_ok(fsp_au_table_read(&back, buf.data, buf.len, &d), &d);
    assert_int_equal(back.nau, t->nau);
    assert_int_equal(back.nexpr, t->nexpr);
    for (a = 0; a < t->nau; a++) {
        assert_string_equal(back.au[a].id, t->au[a].id);
        assert_string_equal(back.au[a].name, t->au[a].name);
        assert_int_equal(back.au[a].ncp, t->au[a].ncp);
        for (j = 0; j < t->au[a].ncp; j++) {
            assert_int_equal(back.au[a].cp[j].row, t->au[a].cp[j].row);
            assert_int_equal(back.au[a].cp[j].col, t->au[a].cp[j].col);
            assert_memory_equal(back.au[a].cp[j].d, t->au[a].cp[j].d, sizeof(fsp_real) * 3);
        }
    }
    for (a = 0; a < t->nexpr; a++) {
        assert_string_equal(back.expr[a].name, t->expr[a].name);
        assert_int_equal(back.expr[a].nuse, t->expr[a].nuse);
        for (j = 0; j < t->expr[a].nuse; j++) {
            assert_string_equal(back.expr[a].use[j].id, t->expr[a].use[j].id);
            assert_near(back.expr[a].use[j].weight, t->expr[a].use[j].weight, 0);
        }
    }
    test_buf_free(&buf);
}

static void crlf_and_comments_read_like_lf(void **state)
{
    static fsp_au_table a, b;
    const char *lf = "facespline-au 1\nau 12L smile\ncp 8 9 0.1 0.2 0.3\nexpr e\nuse 12L 0.5\n";
    const char *crlf = "facespline-au 1\r\n# c\r\nau 12L smile # x\r\n\r\ncp 8 9 0.1 0.2 0.3\r\n"
                       "expr e\r\nuse 12L 0.5\r\n";
    fsp_diag d;
    (void)state;
    assert_ok(fsp_au_table_read(&a, lf, strlen(lf), &d), &d);
    assert_ok(fsp_au_table_read(&b, crlf, strlen(crlf), &d), &d);
    assert_int_equal(a.nau, 1);
    assert_int_equal(b.nau, 1);
    assert_memory_equal(&a.au[0], &b.au[0], sizeof a.au[0]);
    assert_memory_equal(&a.expr[0], &b.expr[0], sizeof a.expr[0]);
}

static const char *const GOOD = "facespline-au 1\n"     /* 1 */
                                "au 12L smile\n"        /* 2 */
                                "cp 8 9 0.1 0.2 0.3\n"  /* 3 */
                                "au 12R smile\n"        /* 4 */
                                "cp 8 6 -0.1 0.2 0.3\n" /* 5 */
                                "au 1 brow\n"           /* 6 */
                                "cp 4 7 0 0.1 0\n"      /* 7 */
                                "expr happy\n"          /* 8 */
                                "use 12 1\n";           /* 9 */

static void bad_au_tables_give_their_code_and_line(void **state)
{
    static const struct {
        const char *text;
        fsp_result code;
        int line;
    } cases[] = {
        { "", FSP_E_TRUNCATED, 1 },
        { "facespline-mask 1\n", FSP_E_MAGIC, 1 },
        { "facespline-au 2\n", FSP_E_VERSION, 1 },
        { "facespline-au 1 x\n", FSP_E_SYNTAX, 1 },
        { "facespline-au 1\ncp 1 1 0 0 0\n", FSP_E_SYNTAX, 2 },
        { "facespline-au 1\nau 12L s\ncp 8 9 nan 0 0\n", FSP_E_NOT_FINITE, 3 },
        { "facespline-au 1\nau 12L s\ncp 8 9 inf 0 0\n", FSP_E_NOT_FINITE, 3 },
        { "facespline-au 1\nau 12L s\ncp 8 9 0 0\n", FSP_E_SYNTAX, 3 },
        { "facespline-au 1\nau 12L s\ncp 8 9 0 0 0 7\n", FSP_E_SYNTAX, 3 },
        { "facespline-au 1\nau 12L s\ncp 13 9 0 0 0\n", FSP_E_RANGE, 3 },
        { "facespline-au 1\nau 12L s\ncp 8 16 0 0 0\n", FSP_E_RANGE, 3 },
        { "facespline-au 1\nau 12L s\ncp -1 9 0 0 0\n", FSP_E_RANGE, 3 },
        { "facespline-au 1\nau 12L s\ncp 8 99999999999999999999 0 0 0\n", FSP_E_RANGE, 3 },
        { "facespline-au 1\nau 12L s\ncp 8 3 0 0 0\n", FSP_E_RANGE, 3 },
        { "facespline-au 1\nau 12R s\ncp 8 12 0 0 0\n", FSP_E_RANGE, 3 },
        { "facespline-au 1\nau 12L s\ncp 8 9 0 0 0\ncp 8 9 1 0 0\n", FSP_E_DUPLICATE, 4 },
        { "facespline-au 1\nau 12L s\nau 12L t\n", FSP_E_DUPLICATE, 3 },
        { "facespline-au 1\nau 12 s\nau 12L t\n", FSP_E_DUPLICATE, 3 },
        { "facespline-au 1\nau 12R s\nau 12 t\n", FSP_E_DUPLICATE, 3 },
        { "facespline-au 1\nau 12X s\n", FSP_E_SYNTAX, 2 },
        { "facespline-au 1\nau 0 s\n", FSP_E_SYNTAX, 2 },
        { "facespline-au 1\nau 100 s\n", FSP_E_SYNTAX, 2 },
        { "facespline-au 1\nau 012 s\n", FSP_E_SYNTAX, 2 },
        { "facespline-au 1\nau 12\n", FSP_E_SYNTAX, 2 },
        { "facespline-au 1\nau 12 a_name_that_is_longer_than_31_bytes\n", FSP_E_TOO_LARGE, 2 },
        { "facespline-au 1\nexpr e\nuse 12 1\n", FSP_E_UNKNOWN_NAME, 3 },
        { "facespline-au 1\nau 12L s\nexpr e\nuse 12 1\n", FSP_E_UNKNOWN_NAME, 4 },
        { "facespline-au 1\nau 12 s\nexpr e\nuse 12 one\n", FSP_E_SYNTAX, 4 },
        { "facespline-au 1\nau 12 s\nexpr e\nuse 12 nan\n", FSP_E_NOT_FINITE, 4 },
        { "facespline-au 1\nau 12 s\nexpr e\nuse 12 1\nuse 12 2\n", FSP_E_DUPLICATE, 5 },
        { "facespline-au 1\nexpr e\nexpr e\n", FSP_E_DUPLICATE, 3 },
        { "facespline-au 1\nuse 12 1\n", FSP_E_SYNTAX, 2 },
        { "facespline-au 1\nau 1 s\nexpr e\ncp 1 1 0 0 0\n", FSP_E_SYNTAX, 4 },
        { "facespline-au 1\nau 1 s\nbogus 3\n", FSP_E_SYNTAX, 3 },
        { "facespline-au 1\nau 1 s\ncp 1 1 0 0 0 garbage\n", FSP_E_SYNTAX, 3 },
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        static fsp_au_table t, before;
        fsp_diag d;
        fsp_result r;
        test_poison(&t, sizeof t);
        before = t;
        memset(&d, 0, sizeof d);
        r = fsp_au_table_read(&t, cases[i].text, strlen(cases[i].text), &d);
        if (r != cases[i].code || d.line != cases[i].line)
            fail_msg("case %zu: got %s line %d (%s), want %s line %d", i, fsp_result_name(r),
                     d.line, d.message, fsp_result_name(cases[i].code), cases[i].line);
        assert_true(d.field[0] != '\0');
        assert_memory_equal(&t, &before, sizeof t);
    }
}

static void too_many_aus_is_too_large_at_its_line(void **state)
{
    static char text[8192];
    static fsp_au_table t;
    size_t n = 0;
    int i;
    fsp_diag d;
    (void)state;
    n += (size_t)snprintf(text + n, sizeof text - n, "facespline-au 1\n");
    for (i = 1; i <= FSP_AU_MAX / 2 + 1; i++)
        n += (size_t)snprintf(text + n, sizeof text - n, "au %dL a\nau %dR a\n", i, i);
    assert_result(fsp_au_table_read(&t, text, n, &d), FSP_E_TOO_LARGE, &d);
    assert_int_equal(d.line, FSP_AU_MAX + 2);
}

/* Every prefix of a good table ending at a line break is a good table with as many AUs as
 * it has `au` lines; every line cut after its keyword is a syntax error on that line. */
static void truncation_at_every_line(void **state)
{
    size_t len = strlen(GOOD), i;
    int line = 1, naus = 0;
    (void)state;
    for (i = 0; i < len; i++) {
        if (GOOD[i] != '\n')
            continue;
        {
            static fsp_au_table t;
            fsp_diag d;
            size_t s = i;
            assert_ok(fsp_au_table_read(&t, GOOD, i + 1, &d), &d);
            while (s > 0 && GOOD[s - 1] != '\n')
                s--;
            if (!strncmp(GOOD + s, "au ", 3))
                naus++;
            assert_int_equal(t.nau, naus);
            if (line > 1) { /* cut after the keyword of this line */
                const char *sp = memchr(GOOD + s, ' ', i - s);
                memset(&d, 0, sizeof d);
                assert_result(fsp_au_table_read(&t, GOOD, (size_t)(sp - GOOD), &d), FSP_E_SYNTAX, &d);
                assert_int_equal(d.line, line);
            }
        }
        line++;
    }
}

static void weight_lists_parse_and_fail_with_column(void **state)
{
    static const struct {
        const char *spec;
        fsp_result code;
        int column;
    } cases[] = {
        { "12=1,1=0.5", FSP_OK, 0 },
        { " 12 = 1 , 1=0.5", FSP_E_SYNTAX, 2 },
        { "12L", FSP_OK, 0 },
        { "", FSP_E_SYNTAX, 1 },
        { "12=1,", FSP_E_SYNTAX, 6 },
        { "12=abc", FSP_E_SYNTAX, 4 },
        { "12=nan", FSP_E_NOT_FINITE, 4 },
        { "12=", FSP_E_SYNTAX, 4 },
        { "1=1,99=1", FSP_E_UNKNOWN_NAME, 5 },
        { "smile=1", FSP_E_SYNTAX, 1 },
    };
    const fsp_au_table *t = default_table();
    size_t i;
    (void)state;
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        fsp_au_weights w, before;
        fsp_diag d;
        fsp_result r;
        fsp_au_weights_clear(&w);
        w.w[3] = 0.25;
        before = w;
        memset(&d, 0, sizeof d);
        r = fsp_au_weights_parse(&w, t, cases[i].spec, strlen(cases[i].spec), &d);
        if (r != cases[i].code || (r != FSP_OK && d.column != cases[i].column))
            fail_msg("'%s': got %s column %d (%s)", cases[i].spec, fsp_result_name(r), d.column,
                     d.message);
        if (r != FSP_OK)
            assert_memory_equal(&w, &before, sizeof w);
    }
    {
        fsp_au_weights w = weights_of(t, "12=1,1=0.5,12L=0.25");
        assert_near(w.w[fsp_au_find(t, "12L")], 1.25, 0);
        assert_near(w.w[fsp_au_find(t, "12R")], 1.0, 0);
        assert_near(w.w[fsp_au_find(t, "1")], 0.5, 0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(default_table_text_equals_the_installed_file),
        cmocka_unit_test(default_table_defines_the_required_aus),
        cmocka_unit_test(default_expressions_use_the_prototype_aus),
        cmocka_unit_test(intensity_zero_is_the_neutral_mask_bit_for_bit),
        cmocka_unit_test(pose_commutes_with_rotation_and_scale),
        cmocka_unit_test(bilateral_au_equals_left_plus_right),
        cmocka_unit_test(symmetric_mask_posed_with_a_bilateral_au_stays_symmetric),
        cmocka_unit_test(brow_aus_move_nothing_below_the_eye_row),
        cmocka_unit_test(lip_corner_puller_moves_nothing_above_the_nose_row),
        cmocka_unit_test(unilateral_aus_move_only_their_side),
        cmocka_unit_test(aus_move_the_face_the_way_their_names_say),
        cmocka_unit_test(blending_is_linear_in_intensity),
        cmocka_unit_test(degenerate_frame_is_an_error_and_leaves_the_output),
        cmocka_unit_test(table_round_trips_through_write_and_read),
        cmocka_unit_test(crlf_and_comments_read_like_lf),
        cmocka_unit_test(bad_au_tables_give_their_code_and_line),
        cmocka_unit_test(too_many_aus_is_too_large_at_its_line),
        cmocka_unit_test(truncation_at_every_line),
        cmocka_unit_test(weight_lists_parse_and_fail_with_column),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
