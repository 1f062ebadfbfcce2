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
    if (!file) /* the project's own data: its absence is a failure */
        fail_msg("no data/share/default.fau (run the tests from the top of the tree)");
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
    /* the unilateral ones: left and right halves */
    assert_true(fsp_au_find(t, "12L") >= 0 && fsp_au_find(t, "12R") >= 0);
    assert_int_equal(fsp_au_find(t, "12"), -1);
}

/* The emotion prototypes (Ekman's), written out independently of the table. */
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

/* The regions of facespline-au(5), written out here: every control point an AU of the
 * default table moves lies in its region (left-half columns; right halves mirrored). */
static void default_aus_move_only_their_documented_regions(void **state)
{
    static const struct { const char *au; int r0, r1, c0, c1; } regions[] = {
        { "1", 1, 4, 5, 10 },  { "2", 1, 4, 9, 13 },  { "4", 1, 4, 8, 12 },
        { "5", 4, 5, 8, 10 },  { "6", 5, 7, 9, 12 },  { "7", 5, 6, 8, 10 },
        { "9", 4, 7, 8, 9 },   { "10", 7, 8, 8, 9 },  { "12", 7, 10, 9, 12 },
        { "15", 8, 10, 9, 12 }, { "17", 9, 11, 6, 9 }, { "20", 7, 9, 9, 10 },
        { "23", 7, 9, 6, 9 },  { "25", 7, 9, 6, 9 },  { "26", 8, 12, 2, 13 },
        { "45", 4, 6, 8, 10 },
    };
    const fsp_au_table *t = default_table();
    int a, j, checked = 0;
    size_t i;
    (void)state;
    for (a = 0; a < t->nau; a++) {
        char num[FSP_AU_ID_MAX];
        size_t n = strlen(t->au[a].id);
        int side = fsp_au_id_side(t->au[a].id, n);
        memcpy(num, t->au[a].id, n + 1);
        if (side != 'B')
            num[n - 1] = '\0';
        for (i = 0; i < sizeof regions / sizeof regions[0]; i++)
            if (!strcmp(regions[i].au, num))
                break;
        if (i == sizeof regions / sizeof regions[0])
            fail_msg("AU %s has no documented region", t->au[a].id);
        for (j = 0; j < t->au[a].ncp; j++) {
            int r = t->au[a].cp[j].row, c = t->au[a].cp[j].col;
            if (side == 'R')
                c = FSP_MASK_COLS - 1 - c;
            if (r < regions[i].r0 || r > regions[i].r1 || c < regions[i].c0 || c > regions[i].c1)
                fail_msg("AU %s moves row %d col %d outside rows %d-%d cols %d-%d", t->au[a].id,
                         t->au[a].cp[j].row, t->au[a].cp[j].col, regions[i].r0, regions[i].r1,
                         regions[i].c0, regions[i].c1);
            checked++;
        }
    }
    assert_true(checked > 100);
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

static void expect_vec3(const fsp_real got[3], double x, double y, double z, double tol)
{
    assert_near(got[0], x, tol);
    assert_near(got[1], y, tol);
    assert_near(got[2], z, tol);
}

/* R = R_y(yaw) R_z(roll): a turn about the up axis after a roll about the view axis. */
static void yaw_roll(double R[3][3], double yaw, double roll)
{
    double cy = cos(yaw), sy = sin(yaw), cr = cos(roll), sr = sin(roll);
    double Ry[3][3] = { { cy, 0, sy }, { 0, 1, 0 }, { -sy, 0, cy } };
    double Rz[3][3] = { { cr, -sr, 0 }, { sr, cr, 0 }, { 0, 0, 1 } };
    int i, j, k;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            R[i][j] = 0;
            for (k = 0; k < 3; k++)
                R[i][j] += Ry[i][k] * Rz[k][j];
        }
}

/* Posing m with t, w, then rotating by R, scaling by s and moving by tr gives the same
 * control points as the rotation, scale and move first and the pose after. */
static void assert_pose_commutes(const fsp_mask *m, double R[3][3], double s, const double tr[3],
                                 const fsp_au_table *t, const fsp_au_weights *w)
{
    static fsp_mask a, b;
    int r, c, k;
    a = *m;
    rotate(R, s, tr, &a); /* rotate and scale, then pose */
    assert_ok(fsp_facs_pose(&a, &a, t, w), NULL);
    assert_ok(fsp_facs_pose(&b, m, t, w), NULL); /* pose, then rotate and scale */
    rotate(R, s, tr, &b);
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++)
            for (k = 0; k < 3; k++)
                assert_near(a.cp[r][c][k], b.cp[r][c][k], 1e-12 * (s + 10));
}

/* The face frame's y is the mask's up (its grid's y) orthogonalised to the eye line, so
 * posing commutes with what keeps that relation: a turn about the up axis, a roll of a
 * face whose frame is the axes (the cylinder mask: y up, looking along z), a scale and a
 * move. (A pitch does not commute, by design: posed_along_the_grids_up_when_pitched.) */
static void pose_commutes_with_turns_about_the_up_rolls_and_scale(void **state)
{
    test_rng rng = { 42 };
    const fsp_au_table *t = default_table();
    fsp_au_weights w = weights_of(t, "12L=0.8,1=0.5,26=0.3,45R=1,4=-0.2");
    int trial, k;
    (void)state;
    for (trial = 0; trial < 20; trial++) {
        fsp_mask m;
        double R[3][3], s = exp(test_rng_uniform(&rng, -3, 3)), tr[3];
        for (k = 0; k < 3; k++)
            tr[k] = test_rng_uniform(&rng, -10, 10);
        yaw_roll(R, test_rng_uniform(&rng, -3.14159, 3.14159), test_rng_uniform(&rng, -1.4, 1.4));
        cylinder_mask(&m);
        assert_pose_commutes(&m, R, s, tr, t, &w);
    }
}

static void matmul3(double o[3][3], double a[3][3], double b[3][3])
{
    int i, j, k;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            o[i][j] = 0;
            for (k = 0; k < 3; k++)
                o[i][j] += a[i][k] * b[k][j];
        }
}

static void rot_x(double R[3][3], double a)
{
    double c = cos(a), s = sin(a);
    double m[3][3] = { { 1, 0, 0 }, { 0, c, -s }, { 0, s, c } };
    memcpy(R, m, sizeof m);
}

/* A face lying on its back in its grid (pitched 90 degrees, looking along the up) takes its
 * four points' frame, which turns with the mask: posing commutes with rotations that keep
 * it lying (75 degrees or more from the up): pitched by up to 13 degrees more or less,
 * then turned about the up. A face frame that kept the grid's up would not commute with
 * the pitch (posed_along_the_grids_up_when_pitched). */
static void pose_commutes_with_any_rotation_of_a_face_lying_in_its_grid(void **state)
{
    test_rng rng = { 7 };
    const fsp_au_table *t = default_table();
    fsp_au_weights w = weights_of(t, "12L=0.8,1=0.5,26=0.3,45R=1,4=-0.2");
    int trial;
    (void)state;
    for (trial = 0; trial < 10; trial++) {
        fsp_mask m;
        double lie[3][3], P[3][3], Y[3][3], R[3][3], zero[3] = { 0, 0, 0 }, tr[3] = { 1, -2, 3 };
        double s = exp(test_rng_uniform(&rng, -2, 2));
        cylinder_mask(&m);
        rot_x(lie, -90 * 3.14159265358979323846 / 180);
        rotate(lie, 1, zero, &m); /* looks along +y */
        rot_x(P, test_rng_uniform(&rng, -13, 13) * 3.14159265358979323846 / 180);
        yaw_roll(Y, test_rng_uniform(&rng, -3.14159, 3.14159), 0);
        matmul3(R, Y, P);
        assert_pose_commutes(&m, R, s, tr, t, &w);
    }
}

/* The cylinder mask pitched 25 degrees about its eye line in its grid (the face looking
 * down): its four points' y pitches with it, the face frame's stays the grid's up. An AU
 * that moves one control point by (0.1, 0.2, 0.3) face-frame units moves it by that times
 * the eye distance along the grid's x, y and z. */
static void posed_along_the_grids_up_when_pitched(void **state)
{
    static const char text[] = "facespline-au 1\nau 1 test\ncp 4 7 0.1 0.2 0.3\n";
    static fsp_au_table t;
    fsp_au_weights w;
    fsp_mask m, p;
    fsp_frame f, old;
    fsp_real pts[FSP_FEATURE_COUNT][3];
    double P[3][3], zero[3] = { 0, 0, 0 }, e[3], unit, b = 25 * 3.14159265358979323846 / 180;
    fsp_diag d;
    int k;
    (void)state;
    assert_ok(fsp_au_table_read(&t, text, sizeof text - 1, &d), &d);
    cylinder_mask(&m);
    rot_x(P, b);
    rotate(P, 1, zero, &m);
    assert_ok(fsp_facs_frame(&f, &m), NULL);
    expect_vec3(f.x, 1, 0, 0, 1e-15);
    expect_vec3(f.y, 0, 1, 0, 1e-15);
    expect_vec3(f.z, 0, 0, 1, 1e-15);
    fsp_mask_feature_points(&m, pts);
    assert_ok(fsp_frame_from_points(&old, (const fsp_real(*)[3])pts), NULL);
    assert_true(old.y[2] > sin(b - 0.05) && old.y[2] < sin(b + 0.05)); /* pitched with it */
    for (k = 0; k < 3; k++)
        e[k] = m.cp[5][9][k] - m.cp[5][6][k];
    unit = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
    fsp_au_weights_clear(&w);
    w.w[0] = 1;
    assert_ok(fsp_facs_pose(&p, &m, &t, &w), NULL);
    expect_vec3((const fsp_real[3]){ p.cp[4][7][0] - m.cp[4][7][0], p.cp[4][7][1] - m.cp[4][7][1],
                                     p.cp[4][7][2] - m.cp[4][7][2] },
                0.1 * unit, 0.2 * unit, 0.3 * unit, 1e-14);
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

/* The paper's faces (Fig. 7) and the prototypes, by what a viewer sees: friendly lifts the
 * mouth corners, angry lowers the brows, sad lifts the inner brows and drops the corners,
 * surprise lifts the brows and drops the jaw. */
static double lift(const fsp_mask *m, const char *expr, int r, int c)
{
    const fsp_au_table *t = default_table();
    fsp_mask p;
    fsp_au_weights w;
    fsp_au_weights_clear(&w);
    assert_ok(fsp_au_weights_add_expr(&w, t, expr, 1.0), NULL);
    assert_ok(fsp_facs_pose(&p, m, t, &w), NULL);
    return p.cp[r][c][1] - m->cp[r][c][1];
}

static void expressions_look_like_their_names(void **state)
{
    fsp_mask m;
    (void)state;
    cylinder_mask(&m);
    assert_true(lift(&m, "friendly", 8, 6) > 0 && lift(&m, "friendly", 8, 9) > 0);
    assert_true(lift(&m, "angry", 4, 8) < 0 && lift(&m, "angry", 4, 7) < 0);
    assert_true(lift(&m, "sad", 4, 7) > 0 && lift(&m, "sad", 8, 9) < 0 && lift(&m, "sad", 8, 6) < 0);
    assert_true(lift(&m, "surprise", 4, 7) > 0 && lift(&m, "surprise", 4, 10) > 0 &&
                lift(&m, "surprise", 11, 7) < 0);
    assert_true(lift(&m, "happiness", 8, 9) > 0 && lift(&m, "happiness", 6, 10) > 0);
    assert_near(lift(&m, "neutral", 8, 9), 0, 0);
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
    tool_membuf buf = { 0 };
    fsp_diag d;
    int a, j;
    (void)state;
    assert_ok(fsp_au_table_write(t, tool_membuf_sink, &buf), NULL);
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
    tool_membuf_free(&buf);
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
        /* |d| <= FSP_AU_MAX_DISPLACEMENT (100) in each component, signed either way */
        { "facespline-au 1\nau 12L s\ncp 8 9 100.000001 0 0\n", FSP_E_RANGE, 3 },
        { "facespline-au 1\nau 12L s\ncp 8 9 0 -101 0\n", FSP_E_RANGE, 3 },
        { "facespline-au 1\nau 12L s\ncp 8 9 0 0 1e97\n", FSP_E_RANGE, 3 },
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
        assert_field_once(&d);
        assert_memory_equal(&t, &before, sizeof t);
    }
}

/* The reader's field and message, exactly: the tools print "PATH:LINE: FIELD: MESSAGE", so
 * the field is named once, by diag.field, and the message says what is wrong with it. */
static void au_table_errors_name_the_field_once(void **state)
{
    static const struct {
        const char *text, *field, *message;
        int line, column;
    } cases[] = {
        { "facespline-au 1\nau 12L s\ncp 8 12 1e97 0 0\n", "cp dx",
          "1e+97 is more than 100 face-frame units (eye distances)", 3, 9 },
        { "facespline-au 1\nau 1 s\ncp 1 1 0 abc 0\n", "cp dy", "'abc' is not a number", 3, 10 },
        { "facespline-au 1\nau 1 s\ncp 1 99 0 0 0\n", "cp col", "99 is outside 0..15", 3, 6 },
        { "facespline-au 1\nau 1 s\ncp 1 1 0 0 0 7\n", "cp", "unexpected '7' after the entry", 3, 14 },
        { "facespline-au 1\nau 1 s\nau 1 t\n", "au", "AU 1 is defined twice", 3, 0 },
        { "facespline-au 1\nau 12L s\ncp 1 2 0 0 0\n", "cp col",
          "column 2 is not on the left (8..15) side of a unilateral AU", 3, 6 },
        { "facespline-au 1\nau 1 s\nexpr e\nuse 1 99\n", "use weight", "99 is outside -10..10", 4, 7 },
        { "facespline-au 1\nau x s\n", "au", "'x' is not an AU identifier (1..99, optionally L or R)", 2, 4 },
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        static fsp_au_table t;
        fsp_diag d;
        memset(&d, 0, sizeof d);
        assert_int_not_equal(fsp_au_table_read(&t, cases[i].text, strlen(cases[i].text), &d), FSP_OK);
        if (d.line != cases[i].line || strcmp(d.field, cases[i].field) != 0 ||
            strcmp(d.message, cases[i].message) != 0 || (cases[i].column && d.column != cases[i].column))
            fail_msg("case %zu: line %d column %d field '%s' message '%s', want line %d column %d field '%s' "
                     "message '%s'", i, d.line, d.column, d.field, d.message, cases[i].line,
                     cases[i].column, cases[i].field, cases[i].message);
    }
}

/* The bound is inclusive: a displacement of exactly 100 eye distances, either sign, reads. */
static void au_displacement_at_the_bound_reads(void **state)
{
    static fsp_au_table t;
    const char *text = "facespline-au 1\nau 12L s\ncp 8 9 100 -100 0\n";
    fsp_diag d;
    (void)state;
    memset(&d, 0, sizeof d);
    assert_ok(fsp_au_table_read(&t, text, strlen(text), &d), &d);
    assert_int_equal(t.au[0].ncp, 1);
    assert_true(t.au[0].cp[0].d[0] == 100 && t.au[0].cp[0].d[1] == -100);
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
        { "12=10,26=-10", FSP_OK, 0 },            /* FSP_AU_MAX_INTENSITY itself */
        { "12=10.000001", FSP_E_RANGE, 4 },
        { "1=1,12L=-1e308", FSP_E_RANGE, 9 },
        { "12=1e39", FSP_E_RANGE, 4 },            /* above FLT_MAX: a glTF weight of inf */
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

static void weights_add_refuses_an_intensity_above_the_bound(void **state)
{
    const fsp_au_table *t = default_table();
    fsp_au_weights w, before;
    (void)state;
    fsp_au_weights_clear(&w);
    assert_int_equal(fsp_au_weights_add(&w, t, "12L", FSP_AU_MAX_INTENSITY), FSP_OK);
    before = w;
    assert_int_equal(fsp_au_weights_add(&w, t, "12L", -10.5), FSP_E_RANGE);
    assert_int_equal(fsp_au_weights_add(&w, t, "26", 1e308), FSP_E_RANGE);
    assert_memory_equal(&w, &before, sizeof w);
}

static void table_refuses_a_use_weight_above_the_bound(void **state)
{
    static const char text[] = "facespline-au 1\nau 12L lip_corner_puller\ncp 8 9 0 0.1 0\n"
                               "expr big\nuse 12L 11\n";
    static fsp_au_table t;
    fsp_diag d;
    (void)state;
    memset(&d, 0, sizeof d);
    if (fsp_au_table_read(&t, text, sizeof text - 1, &d) != FSP_E_RANGE)
        fail_msg("line %d %s: %s", d.line, d.field, d.message);
    assert_int_equal(d.line, 5);
    assert_string_equal(d.field, "use weight");
    assert_non_null(strstr(d.message, "11"));
}


/* ---- against the ICT-FaceKit shapes (../shared/data/ict; skipped when absent) ----
 * An independent check of the default table: the ICT neutral face is scanned into a
 * cylindrical range grid here, fitted with pinned parameters by the core's own fit, posed
 * by an AU, and the surface motion at an ICT landmark is compared with the motion of the
 * matching ICT expression shape at that landmark (the shapes the table was measured from,
 * but through the real scan and fit rather than the measuring script's parameter map). */

#define ICT_FACE_VERTS 9409 /* ICT vertices 0..9408 are the face skin */
#define ICT_ROWS 100
#define ICT_COLS 100

typedef struct ict_mesh {
    int nv, nf;
    double (*v)[3];
    int (*f)[4];
} ict_mesh;

static int ict_load(ict_mesh *m, const char *name, int faces)
{
    char path[512], *buf, *p, *end;
    size_t len;
    int cap = 32768;
    snprintf(path, sizeof path, "%s/ict/%s", test_shared_data(), name);
    buf = test_read_file(path, &len);
    if (!buf)
        return -1;
    m->v = malloc(sizeof *m->v * (size_t)cap);
    m->f = faces ? malloc(sizeof *m->f * (size_t)cap) : NULL;
    m->nv = m->nf = 0;
    for (p = buf, end = buf + len; p < end;) {
        char *nl = memchr(p, '\n', (size_t)(end - p));
        if (!nl)
            nl = end;
        if (p[0] == 'v' && p[1] == ' ' && m->nv < cap) {
            char *q = p + 2;
            int k;
            for (k = 0; k < 3; k++)
                m->v[m->nv][k] = strtod(q, &q);
            m->nv++;
        } else if (faces && p[0] == 'f' && p[1] == ' ' && m->nf < cap) {
            char *q = p + 2;
            int k, n = 0, idx[4] = { 0, 0, 0, 0 };
            for (k = 0; k < 4 && q < nl; k++) {
                long x = strtol(q, &q, 10);
                if (x <= 0)
                    break;
                idx[n++] = (int)x - 1;
                while (q < nl && *q != ' ')
                    q++;
                while (q < nl && *q == ' ')
                    q++;
            }
            if (n >= 3) {
                if (n == 3)
                    idx[3] = -1;
                memcpy(m->f[m->nf++], idx, sizeof idx);
            }
        }
        p = nl + 1;
    }
    free(buf);
    return 0;
}

static void ict_free(ict_mesh *m)
{
    free(m->v);
    free(m->f);
}

/* Cylindrical coordinates of a point: grid column and row (fractional) and radius. */
static void ict_grid_coords(const double p[3], double *row, double *col, double *rad)
{
    const double th0 = -1.3, th1 = 1.3, y0 = 10.5, y1 = -9.5;
    double th = atan2(p[0], p[2]);
    *col = (th - th0) / (th1 - th0) * (ICT_COLS - 1);
    *row = (y0 - p[1]) / (y0 - y1) * (ICT_ROWS - 1);
    *rad = sqrt(p[0] * p[0] + p[2] * p[2]);
}

/* A z-buffer in (row, col): each face triangle rasterised, the outermost surface kept. */
static void ict_scan(fsp_scan *scan, const ict_mesh *m)
{
    static double best[ICT_ROWS * ICT_COLS];
    int f, t, i;
    fsp_scan_reset(scan, ICT_ROWS, ICT_COLS);
    for (i = 0; i < ICT_ROWS * ICT_COLS; i++)
        best[i] = -1;
    for (f = 0; f < m->nf; f++)
        for (t = 0; t < 2; t++) {
            int ids[3] = { m->f[f][0], m->f[f][t + 1], m->f[f][t + 2] }, k, r, c;
            double rr[3], cc[3], rad[3], rlo = 1e9, rhi = -1e9, clo = 1e9, chi = -1e9, det;
            if (ids[2] < 0)
                continue;
            for (k = 0; k < 3; k++) {
                if (ids[k] >= ICT_FACE_VERTS)
                    break;
                ict_grid_coords(m->v[ids[k]], &rr[k], &cc[k], &rad[k]);
                if (m->v[ids[k]][2] < -2.0)
                    break;
                rlo = fmin(rlo, rr[k]); rhi = fmax(rhi, rr[k]);
                clo = fmin(clo, cc[k]); chi = fmax(chi, cc[k]);
            }
            if (k < 3)
                continue;
            det = (rr[1] - rr[0]) * (cc[2] - cc[0]) - (rr[2] - rr[0]) * (cc[1] - cc[0]);
            if (fabs(det) < 1e-12)
                continue;
            for (r = (int)ceil(rlo); r <= (int)floor(rhi); r++)
                for (c = (int)ceil(clo); c <= (int)floor(chi); c++) {
                    double a, b, g, rd;
                    if (r < 0 || r >= ICT_ROWS || c < 0 || c >= ICT_COLS)
                        continue;
                    a = ((rr[1] - r) * (cc[2] - c) - (rr[2] - r) * (cc[1] - c)) / det;
                    b = ((rr[2] - r) * (cc[0] - c) - (rr[0] - r) * (cc[2] - c)) / det;
                    g = 1 - a - b;
                    if (a < -1e-9 || b < -1e-9 || g < -1e-9)
                        continue;
                    rd = a * rad[0] + b * rad[1] + g * rad[2];
                    if (rd > best[r * ICT_COLS + c]) {
                        best[r * ICT_COLS + c] = rd;
                        for (k = 0; k < 3; k++)
                            scan->xyz[r * ICT_COLS + c][k] = a * m->v[ids[0]][k] +
                                                             b * m->v[ids[1]][k] +
                                                             g * m->v[ids[2]][k];
                        scan->valid[r * ICT_COLS + c] = 1;
                    }
                }
        }
}

/* The (u, w) of the surface point nearest p: a coarse search, then a finer one. */
static void nearest_uw(const fsp_mask *m, const double p[3], double *bu, double *bw)
{
    double best = 1e300, step = 0.1, cu = 5, cw = 6.5, span_u = 5, span_w = 6.5;
    int pass;
    for (pass = 0; pass < 3; pass++) {
        double u, w, lo_u = fmax(0, cu - span_u), hi_u = fmin(10, cu + span_u);
        double lo_w = fmax(0, cw - span_w), hi_w = fmin(13, cw + span_w);
        for (u = lo_u; u <= hi_u + 1e-12; u += step)
            for (w = lo_w; w <= hi_w + 1e-12; w += step) {
                double q[FSP_MASK_DIM], d;
                fsp_mask_eval(m, u, w, q, NULL, NULL);
                d = (q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) +
                    (q[2] - p[2]) * (q[2] - p[2]);
                if (d < best) {
                    best = d;
                    *bu = u;
                    *bw = w;
                }
            }
        cu = *bu;
        cw = *bw;
        span_u = span_w = 3 * step;
        step /= 10;
    }
}

static void default_table_reproduces_the_ict_shapes_on_a_fitted_ict_face(void **state)
{
    static const struct {
        const char *spec, *shape;
        int landmark;
    } cases[] = {
        { "12L=1", "mouthSmile_L.obj", 54 },
        { "12R=1", "mouthSmile_R.obj", 48 },
        { "15L=1", "mouthFrown_L.obj", 54 },
        { "1=1", "browInnerUp_L.obj", 22 },
        { "2L=1", "browOuterUp_L.obj", 25 },
        { "4L=1", "browDown_L.obj", 23 },
        { "26=1", "jawOpen.obj", 8 },
        { "26=1", "jawOpen.obj", 57 },
        { "45L=1", "eyeBlink_L.obj", 44 },
    };
    static const int lm_idx[68] = {
        1225, 1888, 1052, 367, 1719, 1722, 2199, 1447, 966, 3661, 4390, 3927, 3924, 2608, 3272,
        4088, 3443, 268, 493, 1914, 2044, 1401, 3615, 4240, 4114, 2734, 2509, 978, 4527, 4942,
        4857, 1140, 2075, 1147, 4269, 3360, 1507, 1542, 1537, 1528, 1518, 1511, 3742, 3751,
        3756, 3721, 3725, 3732, 5708, 5695, 2081, 0, 4275, 6200, 6213, 6346, 6461, 5518, 5957,
        5841, 5702, 5711, 5533, 6216, 6207, 6470, 5517, 5966 };
    static fsp_scan scan;
    static fsp_params params;
    static ict_mesh neutral;
    fsp_landmarks lm;
    fsp_mask mask;
    fsp_diag d;
    void *work;
    size_t i, wsize;
    int k, j;
    (void)state;
    if (!test_shared_data())
        skip(); /* no ../shared/data */
    if (ict_load(&neutral, "generic_neutral_mesh.obj", 1) != 0 || neutral.nv < ICT_FACE_VERTS) {
        print_message("skip: no ICT neutral mesh in %s/ict\n", test_shared_data());
        skip();
    }
    if (!scan.xyz) {
        test_scan_alloc(&scan, ICT_ROWS, ICT_COLS);
        test_params_alloc(&params, ICT_ROWS, ICT_COLS);
    }
    ict_scan(&scan, &neutral);
    {   /* the four characteristic points from the Multi-PIE landmarks */
        double eye[2][3] = { { 0, 0, 0 }, { 0, 0, 0 } }, rad;
        for (j = 0; j < 6; j++)
            for (k = 0; k < 3; k++) {
                eye[0][k] += neutral.v[lm_idx[36 + j]][k] / 6;
                eye[1][k] += neutral.v[lm_idx[42 + j]][k] / 6;
            }
        ict_grid_coords(eye[0], &lm.row[FSP_RIGHT_EYE], &lm.col[FSP_RIGHT_EYE], &rad);
        ict_grid_coords(eye[1], &lm.row[FSP_LEFT_EYE], &lm.col[FSP_LEFT_EYE], &rad);
        ict_grid_coords(neutral.v[lm_idx[48]], &lm.row[FSP_RIGHT_MOUTH], &lm.col[FSP_RIGHT_MOUTH], &rad);
        ict_grid_coords(neutral.v[lm_idx[54]], &lm.row[FSP_LEFT_MOUTH], &lm.col[FSP_LEFT_MOUTH], &rad);
    }
    assert_ok(fsp_param_pinned(&params, &scan, &lm, &d), &d);
    wsize = fsp_fit_workspace_size(&scan);
    work = malloc(wsize);
    fsp_mask_init(&mask);
    fsp_mask_default_trims(&mask);
    assert_ok(fsp_fit_grid(&mask, &scan, &params, NULL, work, wsize, NULL, &d), &d);
    free(work);
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        static ict_mesh shape;
        fsp_mask posed;
        double u = 0, w = 0, a[FSP_MASK_DIM], b[FSP_MASK_DIM], dm[3], di[3], nm = 0, ni = 0, dot = 0;
        const double *p = neutral.v[lm_idx[cases[i].landmark]];
        assert_int_equal(ict_load(&shape, cases[i].shape, 0), 0);
        posed_by(&posed, &mask, default_table(), cases[i].spec);
        nearest_uw(&mask, p, &u, &w);
        fsp_mask_eval(&mask, u, w, a, NULL, NULL);
        fsp_mask_eval(&posed, u, w, b, NULL, NULL);
        for (k = 0; k < 3; k++) {
            dm[k] = b[k] - a[k];
            di[k] = shape.v[lm_idx[cases[i].landmark]][k] - p[k];
            nm += dm[k] * dm[k];
            ni += di[k] * di[k];
            dot += dm[k] * di[k];
        }
        nm = sqrt(nm);
        ni = sqrt(ni);
        print_message("%-6s vs %-18s at landmark %2d (u %.2f w %.2f): mask %.3f cm, ICT %.3f cm, "
                      "ratio %.2f, cosine %.3f\n", cases[i].spec, cases[i].shape,
                      cases[i].landmark, u, w, nm, ni, nm / ni, dot / (nm * ni));
        ict_free(&shape);
        if (!(dot / (nm * ni) > 0.9 && nm / ni > 0.6 && nm / ni < 1.6))
            fail_msg("AU %s does not move landmark %d like %s", cases[i].spec, cases[i].landmark,
                     cases[i].shape);
    }
    ict_free(&neutral);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(default_table_text_equals_the_installed_file),
        cmocka_unit_test(weights_add_refuses_an_intensity_above_the_bound),
        cmocka_unit_test(table_refuses_a_use_weight_above_the_bound),
        cmocka_unit_test(default_table_defines_the_required_aus),
        cmocka_unit_test(default_expressions_use_the_prototype_aus),
        cmocka_unit_test(default_aus_move_only_their_documented_regions),
        cmocka_unit_test(intensity_zero_is_the_neutral_mask_bit_for_bit),
        cmocka_unit_test(pose_commutes_with_turns_about_the_up_rolls_and_scale),
        cmocka_unit_test(pose_commutes_with_any_rotation_of_a_face_lying_in_its_grid),
        cmocka_unit_test(posed_along_the_grids_up_when_pitched),
        cmocka_unit_test(bilateral_au_equals_left_plus_right),
        cmocka_unit_test(symmetric_mask_posed_with_a_bilateral_au_stays_symmetric),
        cmocka_unit_test(brow_aus_move_nothing_below_the_eye_row),
        cmocka_unit_test(lip_corner_puller_moves_nothing_above_the_nose_row),
        cmocka_unit_test(unilateral_aus_move_only_their_side),
        cmocka_unit_test(aus_move_the_face_the_way_their_names_say),
        cmocka_unit_test(expressions_look_like_their_names),
        cmocka_unit_test(blending_is_linear_in_intensity),
        cmocka_unit_test(degenerate_frame_is_an_error_and_leaves_the_output),
        cmocka_unit_test(table_round_trips_through_write_and_read),
        cmocka_unit_test(crlf_and_comments_read_like_lf),
        cmocka_unit_test(bad_au_tables_give_their_code_and_line),
        cmocka_unit_test(au_table_errors_name_the_field_once),
        cmocka_unit_test(au_displacement_at_the_bound_reads),
        cmocka_unit_test(too_many_aus_is_too_large_at_its_line),
        cmocka_unit_test(truncation_at_every_line),
        cmocka_unit_test(weight_lists_parse_and_fail_with_column),
        cmocka_unit_test(default_table_reproduces_the_ict_shapes_on_a_fitted_ict_face),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
