/* tests/test_register.c — registered parameters: pinned (u, w) corrected to a template. */
#include <math.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>

#include "testutil.h"

/* A 101 x 131 grid whose pinned parameters are u = g / 10, w = h / 10 exactly: the
 * points at rows 40 and 70 and columns 50 and 80 put the pinned warp's knots on a line. */
#define PI 3.14159265358979323846
#define ROWS 101
#define COLS 131

static fsp_scan tscan, hscan;
static fsp_params params, pinned;
static fsp_template tpl;
static void *work;
static size_t work_size;
static fsp_landmarks lm;

/* A surface with a feature every 1.5 knot spans: bumps of 0.6 spans in z over the plane
 * x = w, y = -u (the face frame's x along w, y up). */
static void surface(fsp_real u, fsp_real w, fsp_real p[3], fsp_real seed)
{
    fsp_real z = 0;
    int a, b;
    for (a = 0; a < 8; a++)
        for (b = 0; b < 10; b++) {
            fsp_real cu = 0.5 + 1.5 * a + 0.3 * sin(seed + a * 1.7 + b), cw = 0.3 + 1.5 * b;
            fsp_real h = 0.25 + 0.1 * cos(seed + 3.1 * a + 2.3 * b);
            fsp_real d2 = (u - cu) * (u - cu) + (w - cw) * (w - cw);
            z += h * exp(-d2 / (2 * 0.6 * 0.6));
        }
    p[0] = w;
    p[1] = -u;
    p[2] = z;
}

/* The known correction: 0 at the four points ((u-4)(u-7) + (w-5)(w-8) vanishes there)
 * and du on u = 0, 10, dw on w = 0, 13; amplitude `amp` knot spans. */
static void known_shift(fsp_real u, fsp_real w, fsp_real amp, fsp_real d[2])
{
    fsp_real q = ((u - 4) * (u - 7) + (w - 5) * (w - 8)) / 20;
    d[0] = amp * sin(PI * u / 10) * q;
    d[1] = -0.8 * amp * sin(PI * w / 13) * q;
}

/* scan sample (g, h) = surface at (u, w) + amp * shift(u, w), with u = g / 10, w = h / 10 */
static void make_scan(fsp_scan *s, fsp_real amp, fsp_real seed)
{
    int g, h;
    fsp_scan_reset(s, ROWS, COLS);
    for (g = 0; g < ROWS; g++)
        for (h = 0; h < COLS; h++) {
            fsp_real u = g / 10.0, w = h / 10.0, d[2];
            known_shift(u, w, amp, d);
            surface(u + d[0], w + d[1], s->xyz[g * COLS + h], seed);
            s->valid[g * COLS + h] = 1;
        }
}

static int setup(void **state)
{
    (void)state;
    test_scan_alloc(&tscan, ROWS, COLS);
    test_scan_alloc(&hscan, ROWS, COLS);
    test_params_alloc(&params, ROWS, COLS);
    test_params_alloc(&pinned, ROWS, COLS);
    work_size = fsp_register_workspace_size(ROWS, COLS);
    work = malloc(work_size);
    lm.row[FSP_RIGHT_EYE] = lm.row[FSP_LEFT_EYE] = 40;
    lm.row[FSP_RIGHT_MOUTH] = lm.row[FSP_LEFT_MOUTH] = 70;
    lm.col[FSP_RIGHT_EYE] = lm.col[FSP_RIGHT_MOUTH] = 50;
    lm.col[FSP_LEFT_EYE] = lm.col[FSP_LEFT_MOUTH] = 80;
    return work ? 0 : -1;
}

static void make_template(fsp_real seed)
{
    make_scan(&tscan, 0, seed);
    assert_ok(fsp_param_pinned(&pinned, &tscan, &lm, NULL), NULL);
    assert_ok(fsp_template_from_scan(&tpl, &tscan, &pinned, &lm, work, work_size, NULL), NULL);
}

static void pinned_is_the_uniform_grid(void **state)
{
    int g, h;
    (void)state;
    make_scan(&tscan, 0, 0);
    assert_ok(fsp_param_pinned(&pinned, &tscan, &lm, NULL), NULL);
    for (g = 0; g < ROWS; g++)
        for (h = 0; h < COLS; h++) {
            assert_near(pinned.uw[g * COLS + h][0], g / 10.0, 1e-12);
            assert_near(pinned.uw[g * COLS + h][1], h / 10.0, 1e-12);
        }
}

static void the_template_itself_gets_no_correction(void **state)
{
    fsp_register_report rep;
    int i;
    (void)state;
    make_template(0);
    assert_ok(fsp_param_pinned(&pinned, &tscan, &lm, NULL), NULL);
    test_poison(params.uw, sizeof params.uw[0] * ROWS * COLS);
    assert_ok(fsp_param_register(&params, &tscan, &lm, &tpl, NULL, work, work_size, &rep, NULL), NULL);
    assert_int_equal(params.kind, FSP_PARAM_REGISTERED);
    assert_int_equal(params.separable, 0);
    for (i = 0; i < ROWS * COLS; i++) {
        assert_near(params.uw[i][0], pinned.uw[i][0], 1e-9);
        assert_near(params.uw[i][1], pinned.uw[i][1], 1e-9);
    }
    assert_near(rep.max_shift, 0, 1e-9);
}

/* A plane pitched by 10 degrees about the eye line (z = tan 10deg * u): in the grid's-up
 * face frame (fsp_facs_frame's) its normal leans 10 degrees up, (0, sin 10deg, cos 10deg);
 * the eye-to-mouth line would pitch with the plane and give (0, 0, 1). */
static void the_features_are_in_the_grids_up_frame(void **state)
{
    const double k = tan(10 * PI / 180);
    int g, h, i, j, n = 0;
    (void)state;
    fsp_scan_reset(&tscan, ROWS, COLS);
    for (g = 0; g < ROWS; g++)
        for (h = 0; h < COLS; h++) {
            tscan.xyz[g * COLS + h][0] = h / 10.0;
            tscan.xyz[g * COLS + h][1] = -g / 10.0;
            tscan.xyz[g * COLS + h][2] = k * g / 10.0;
            tscan.valid[g * COLS + h] = 1;
        }
    assert_ok(fsp_param_pinned(&pinned, &tscan, &lm, NULL), NULL);
    assert_ok(fsp_template_from_scan(&tpl, &tscan, &pinned, &lm, work, work_size, NULL), NULL);
    for (i = 0; i < FSP_TEMPLATE_NU; i++)
        for (j = 0; j < FSP_TEMPLATE_NW; j++) {
            if (!tpl.valid[i][j])
                continue;
            assert_near(tpl.nrm[i][j][0], 0, 1e-9);
            assert_near(tpl.nrm[i][j][1], sin(10 * PI / 180), 1e-9);
            assert_near(tpl.nrm[i][j][2], cos(10 * PI / 180), 1e-9);
            n++;
        }
    assert_true(n > FSP_TEMPLATE_NU * FSP_TEMPLATE_NW / 2);
}

/* The same surface under a known smooth shift of its parameters: registration recovers
 * the shift (the head's sample at pinned p is the template's skin at p + shift(p)). */
static void registration_recovers_a_known_parameter_shift(void **state)
{
    fsp_register_report rep;
    double se = 0, s0 = 0;
    int g, h, n = 0;
    (void)state;
    make_template(0);
    make_scan(&hscan, 0.3, 0);
    assert_ok(fsp_param_register(&params, &hscan, &lm, &tpl, NULL, work, work_size, &rep, NULL), NULL);
    for (g = 10; g < ROWS - 10; g++)
        for (h = 10; h < COLS - 10; h++) {
            fsp_real d[2], u = g / 10.0, w = h / 10.0;
            const fsp_real *p = params.uw[g * COLS + h];
            known_shift(u, w, 0.3, d);
            se += (p[0] - u - d[0]) * (p[0] - u - d[0]) + (p[1] - w - d[1]) * (p[1] - w - d[1]);
            s0 += d[0] * d[0] + d[1] * d[1];
            n++;
        }
    print_message("known shift rms %.4f, error after registration rms %.4f (cost %.5f -> %.5f)\n", sqrt(s0 / n),
                  sqrt(se / n), rep.cost_before, rep.cost_after);
    assert_true(sqrt(s0 / n) > 0.1);
    assert_true(sqrt(se / n) < 0.25 * sqrt(s0 / n));
}

/* A shift with detail on the scale of a few knot spans (periods 5 along u and 6.5 along w),
 * still 0 at the four points and du on u = 0, 10, dw on w = 0, 13. */
static void fine_shift(fsp_real u, fsp_real w, fsp_real amp, fsp_real d[2])
{
    fsp_real q = ((u - 4) * (u - 7) + (w - 5) * (w - 8)) / 20;
    d[0] = amp * sin(2 * PI * u / 5) * q;
    d[1] = -0.8 * amp * sin(2 * PI * w / 6.5) * q;
}

/* rms of the registered parameters' error against the fine shift, over the inner samples */
static double fine_shift_error(fsp_real amp, double *rms_shift)
{
    double se = 0, s0 = 0;
    int g, h, n = 0;
    for (g = 10; g < ROWS - 10; g++)
        for (h = 10; h < COLS - 10; h++) {
            fsp_real d[2], u = g / 10.0, w = h / 10.0;
            const fsp_real *p = params.uw[g * COLS + h];
            fine_shift(u, w, amp, d);
            se += (p[0] - u - d[0]) * (p[0] - u - d[0]) + (p[1] - w - d[1]) * (p[1] - w - d[1]);
            s0 += d[0] * d[0] + d[1] * d[1];
            n++;
        }
    *rms_shift = sqrt(s0 / n);
    return sqrt(se / n);
}

/* The default field has a span per knot span: it follows a shift whose detail a field of
 * 5 x 7 spans (two knot spans each) cannot hold. */
static void the_default_field_follows_a_shift_of_finer_detail(void **state)
{
    fsp_register_desc coarse;
    double e_default, e_coarse, s0;
    int g, h;
    (void)state;
    make_template(0);
    fsp_scan_reset(&hscan, ROWS, COLS);
    for (g = 0; g < ROWS; g++)
        for (h = 0; h < COLS; h++) {
            fsp_real u = g / 10.0, w = h / 10.0, d[2];
            fine_shift(u, w, 0.3, d);
            surface(u + d[0], w + d[1], hscan.xyz[g * COLS + h], 0);
            hscan.valid[g * COLS + h] = 1;
        }
    assert_ok(fsp_param_register(&params, &hscan, &lm, &tpl, NULL, work, work_size, NULL, NULL), NULL);
    e_default = fine_shift_error(0.3, &s0);
    memset(&coarse, 0, sizeof coarse);
    coarse.spans_u = 5;
    coarse.spans_w = 7;
    assert_ok(fsp_param_register(&params, &hscan, &lm, &tpl, &coarse, work, work_size, NULL, NULL), NULL);
    e_coarse = fine_shift_error(0.3, &s0);
    print_message("fine shift rms %.4f, error after registration: default %.4f, 5 x 7 spans %.4f\n", s0,
                  e_default, e_coarse);
    assert_true(s0 > 0.1);
    assert_true(e_default < 0.75 * s0);
    assert_true(e_default < 0.8 * e_coarse);
}

static int rows_and_columns_rise(const fsp_params *p)
{
    int g, h;
    for (g = 0; g < p->rows; g++)
        for (h = 0; h < p->cols; h++) {
            int i = g * p->cols + h;
            if (h + 1 < p->cols && !(p->uw[i + 1][1] > p->uw[i][1]))
                return 0;
            if (g + 1 < p->rows && !(p->uw[i + p->cols][0] > p->uw[i][0]))
                return 0;
        }
    return 1;
}

/* Random surfaces, random shifts (up to 1.5 spans: beyond what the field may take),
 * random points, weak smoothing: every grid row and column rises, the samples at the four
 * points keep their Greville values exactly, the first and last rows keep u and the
 * first and last columns w, and no sample moves by more than the bound. */
static void random_inputs_stay_monotone_with_the_points_exact(void **state)
{
    test_rng rng = { 12345 };
    int trial, folded = 0;
    (void)state;
    for (trial = 0; trial < 12; trial++) {
        fsp_register_desc desc;
        fsp_register_report rep;
        fsp_landmarks l;
        int f, g, h;
        double mx = 0;
        memset(&desc, 0, sizeof desc);
        desc.smooth = trial % 2 ? 1e-7 : 0;
        desc.max_shift = trial % 3 ? 0 : 0.4;
        if (trial % 4 == 3) {
            /* the finest field, almost no smoothing, a loose bound: a field that folds */
            desc.spans_u = 10;
            desc.spans_w = 13;
            desc.smooth = 1e-12;
            desc.max_shift = 8;
        }
        make_scan(&tscan, 0, test_rng_uniform(&rng, 0, 6));
        make_scan(&hscan, test_rng_uniform(&rng, -1.5, 1.5), test_rng_uniform(&rng, 0, 6));
        l.row[FSP_RIGHT_EYE] = (fsp_real)(int)test_rng_uniform(&rng, 30, 45);
        l.row[FSP_LEFT_EYE] = (fsp_real)(int)test_rng_uniform(&rng, 30, 45);
        l.row[FSP_RIGHT_MOUTH] = (fsp_real)(int)test_rng_uniform(&rng, 62, 80);
        l.row[FSP_LEFT_MOUTH] = (fsp_real)(int)test_rng_uniform(&rng, 62, 80);
        l.col[FSP_RIGHT_EYE] = (fsp_real)(int)test_rng_uniform(&rng, 40, 58);
        l.col[FSP_RIGHT_MOUTH] = (fsp_real)(int)test_rng_uniform(&rng, 40, 58);
        l.col[FSP_LEFT_EYE] = (fsp_real)(int)test_rng_uniform(&rng, 72, 90);
        l.col[FSP_LEFT_MOUTH] = (fsp_real)(int)test_rng_uniform(&rng, 72, 90);
        assert_ok(fsp_param_pinned(&pinned, &tscan, &lm, NULL), NULL);
        assert_ok(fsp_template_from_scan(&tpl, &tscan, &pinned, &lm, work, work_size, NULL), NULL);
        assert_ok(fsp_param_register(&params, &hscan, &l, &tpl, &desc, work, work_size, &rep, NULL), NULL);
        assert_ok(fsp_param_pinned(&pinned, &hscan, &l, NULL), NULL);
        assert_true(rows_and_columns_rise(&params));
        for (f = 0; f < FSP_FEATURE_COUNT; f++) {
            int i = (int)l.row[f] * COLS + (int)l.col[f], r, c;
            fsp_feature_cp((fsp_feature)f, &r, &c);
            assert_true(params.uw[i][0] == (fsp_real)(r - 1));
            assert_true(params.uw[i][1] == (fsp_real)(c - 1));
        }
        for (g = 0; g < ROWS; g++)
            for (h = 0; h < COLS; h++) {
                int i = g * COLS + h;
                double du = params.uw[i][0] - pinned.uw[i][0], dw = params.uw[i][1] - pinned.uw[i][1];
                double near = 1e30;
                int q;
                for (q = 0; q < FSP_FEATURE_COUNT; q++) {
                    int r, c;
                    fsp_feature_cp((fsp_feature)q, &r, &c);
                    near = fmin(near, fmax(fabs(pinned.uw[i][0] - (r - 1)), fabs(pinned.uw[i][1] - (c - 1))));
                }
                if (near <= 0.5) /* the default hold: these keep their pinned parameters */
                    assert_true(du == 0 && dw == 0);
                if (g == 0 || g == ROWS - 1)
                    assert_true(du == 0);
                if (h == 0 || h == COLS - 1)
                    assert_true(dw == 0);
                mx = fmax(mx, sqrt(du * du + dw * dw));
            }
        assert_true(mx <= (desc.max_shift > 0 ? desc.max_shift : 1.0) + 1e-12);
        folded += rep.scale < 1 && rep.max_shift < (desc.max_shift > 0 ? desc.max_shift : 1.0) * 0.99;
        assert_near(mx, rep.max_shift, 1e-12);
    }
    print_message("%d of 12 fields were scaled down so as not to fold\n", folded);
    assert_true(folded > 0);
}

static void bad_input_is_refused_and_leaves_the_parameters(void **state)
{
    static fsp_template bad;
    fsp_register_desc desc;
    fsp_diag diag;
    int i;
    (void)state;
    make_template(0);
    make_scan(&hscan, 0.2, 0);
    params.rows = params.cols = -5;
    test_poison_reals(&params.uw[0][0], 2 * (size_t)ROWS * COLS);
    assert_result(fsp_param_register(&params, &hscan, &lm, NULL, NULL, work, work_size, NULL, &diag),
                  FSP_E_MISSING, &diag);
    assert_result(fsp_param_register(&params, &hscan, &lm, &tpl, NULL, work, work_size - 1, NULL, &diag),
                  FSP_E_BUFFER, &diag);
    assert_result(fsp_param_register(&params, &hscan, &lm, &tpl, NULL, NULL, work_size, NULL, &diag),
                  FSP_E_BUFFER, &diag);
    memset(&desc, 0, sizeof desc);
    desc.smooth = -1;
    assert_result(fsp_param_register(&params, &hscan, &lm, &tpl, &desc, work, work_size, NULL, &diag),
                  FSP_E_RANGE, &diag);
    assert_string_equal(diag.field, "smooth");
    memset(&desc, 0, sizeof desc);
    desc.spans_u = 11;
    desc.spans_w = 7;
    assert_result(fsp_param_register(&params, &hscan, &lm, &tpl, &desc, work, work_size, NULL, &diag),
                  FSP_E_RANGE, &diag);
    /* a template with a NaN, with a normal not of unit length, with too few nodes */
    bad = tpl;
    bad.pos[20][30][1] = NAN;
    assert_result(fsp_param_register(&params, &hscan, &lm, &bad, NULL, work, work_size, NULL, &diag),
                  FSP_E_NOT_FINITE, &diag);
    assert_int_equal(diag.index, 20 * FSP_TEMPLATE_NW + 30);
    bad = tpl;
    bad.nrm[5][6][2] *= 2;
    assert_result(fsp_param_register(&params, &hscan, &lm, &bad, NULL, work, work_size, NULL, &diag),
                  FSP_E_RANGE, &diag);
    memset(&bad, 0, sizeof bad);
    assert_result(fsp_param_register(&params, &hscan, &lm, &bad, NULL, work, work_size, NULL, &diag),
                  FSP_E_TOO_FEW_POINTS, &diag);
    /* a degenerate face frame: every sample at one point */
    for (i = 0; i < ROWS * COLS; i++)
        hscan.xyz[i][0] = hscan.xyz[i][1] = hscan.xyz[i][2] = 1.5;
    assert_result(fsp_param_register(&params, &hscan, &lm, &tpl, NULL, work, work_size, NULL, &diag),
                  FSP_E_DEGENERATE, &diag);
    assert_result(fsp_template_from_scan(&bad, &hscan, &pinned, &lm, work, work_size, &diag), FSP_E_DEGENERATE,
                  &diag);
    assert_int_equal(params.rows, -5);
    assert_int_equal(params.cols, -5);
    assert_true(params.uw[0][0] == TEST_POISON);
    assert_true(params.uw[ROWS * COLS - 1][1] == TEST_POISON);
}

/* An eye opening modelled as a hole: the points' samples are missing, the frame takes the
 * nearest skin, and the registration still recovers the shift. */
static void points_in_holes_take_the_nearest_skin(void **state)
{
    fsp_register_report rep;
    int f, g, h;
    (void)state;
    make_template(0);
    make_scan(&hscan, 0.3, 0);
    for (f = 0; f < 2; f++)
        for (g = -3; g <= 3; g++)
            for (h = -4; h <= 4; h++)
                hscan.valid[((int)lm.row[f] + g) * COLS + (int)lm.col[f] + h] = 0;
    assert_ok(fsp_param_register(&params, &hscan, &lm, &tpl, NULL, work, work_size, &rep, NULL), NULL);
    assert_true(rep.rms_shift > 0.05);
    /* and with no skin within the search, refused naming the point */
    for (g = 0; g < ROWS; g++)
        for (h = 0; h < 70; h++)
            hscan.valid[g * COLS + h] = 0;
    {
        fsp_diag diag;
        assert_result(fsp_param_register(&params, &hscan, &lm, &tpl, NULL, work, work_size, &rep, &diag),
                      FSP_E_LANDMARKS, &diag);
        assert_string_equal(diag.field, "right_eye");
    }
}

/* The template's text reads back to the written values (nine digits), with CRLF and
 * comments too; every bad input gets its code and line, and leaves the output untouched. */
static void template_file_reads_back_and_refuses_bad_input(void **state)
{
    static fsp_template back, out;
    static const struct {
        const char *text;
        fsp_result r;
        int line;
    } bad[] = {
        { "", FSP_E_TRUNCATED, 1 },
        { "facespline-templat 1\n", FSP_E_MAGIC, 1 },
        { "facespline-template 2\n", FSP_E_VERSION, 1 },
        { "facespline-template 1\n", FSP_E_MISSING, 1 },
        { "facespline-template 1\nnode 0 0 0 0 0 0 0 1\n", FSP_E_MISSING, 2 },
        { "facespline-template 1\nlattice 51 66 0.25\n", FSP_E_RANGE, 2 },
        { "facespline-template 1\nlattice 50 66 0.2\n", FSP_E_RANGE, 2 },
        { "facespline-template 1\nlattice 51 66 0.2\nlattice 51 66 0.2\n", FSP_E_DUPLICATE, 3 },
        { "facespline-template 1\nlattice 51 66 0.2\nnode 51 0 0 0 0 0 0 1\n", FSP_E_RANGE, 3 },
        { "facespline-template 1\nlattice 51 66 0.2\nnode 0 99999999999999999999 0 0 0 0 0 1\n", FSP_E_RANGE, 3 },
        { "facespline-template 1\nlattice 51 66 0.2\nnode 0 0 nan 0 0 0 0 1\n", FSP_E_NOT_FINITE, 3 },
        { "facespline-template 1\nlattice 51 66 0.2\nnode 0 0 0 inf 0 0 0 1\n", FSP_E_NOT_FINITE, 3 },
        { "facespline-template 1\nlattice 51 66 0.2\nnode 0 0 0 0 0 0 0 2\n", FSP_E_RANGE, 3 },
        { "facespline-template 1\nlattice 51 66 0.2\nnode 0 0 0 0 0 0 0 1 7\n", FSP_E_SYNTAX, 3 },
        { "facespline-template 1\nlattice 51 66 0.2\nnode 0 0 0 0 0 0 0\n", FSP_E_SYNTAX, 3 },
        { "facespline-template 1\nlattice 51 66 0.2\nnodes 0 0 0 0 0 0 0 1\n", FSP_E_SYNTAX, 3 },
        { "facespline-template 1\nlattice 51 66 0.2\nnode 0 0 0 0 0 0 0 1\nnode 0 0 0 0 0 0 0 1\n",
          FSP_E_DUPLICATE, 4 },
        { "facespline-template 1\nlattice 51 66 0.2\nnode 0 0 0 0 0 0 0 1\n", FSP_E_TOO_FEW_POINTS, 3 },
    };
    tool_membuf text = { NULL, 0, 0 };
    char *crlf, *copy;
    size_t k, n, m = 0, cut;
    int i, j, a, lines = 0;
    fsp_diag diag;
    (void)state;
    make_template(0);
    assert_ok(fsp_template_write(&tpl, tool_membuf_sink, &text), NULL);
    assert_ok(fsp_template_read(&back, text.data, text.len, &diag), &diag);
    for (i = 0; i < FSP_TEMPLATE_NU; i++)
        for (j = 0; j < FSP_TEMPLATE_NW; j++) {
            assert_int_equal(back.valid[i][j], tpl.valid[i][j]);
            for (a = 0; a < 3; a++) {
                assert_near(back.pos[i][j][a], tpl.pos[i][j][a], 5e-7);
                assert_near(back.nrm[i][j][a], tpl.nrm[i][j][a], 5e-7);
            }
        }
    /* CRLF line ends and a comment: the same values */
    crlf = malloc(2 * text.len + 64);
    assert_non_null(crlf);
    n = 0;
    for (k = 0; k < text.len; k++) {
        if (text.data[k] == '\n') {
            crlf[n++] = '\r';
            lines++;
        }
        crlf[n++] = text.data[k];
    }
    n += (size_t)sprintf(crlf + n, "# made by a test\r\n");
    memset(&out, 0, sizeof out);
    assert_ok(fsp_template_read(&out, crlf, n, &diag), &diag);
    assert_true(memcmp(out.valid, back.valid, sizeof out.valid) == 0);
    assert_true(out.pos[25][33][1] == back.pos[25][33][1]);
    /* cut after every line: the first lines lack the lattice or too few nodes follow */
    for (k = 0, cut = 0; k < text.len && cut < 40; k++)
        if (text.data[k] == '\n') {
            fsp_result r;
            out.pos[0][0][0] = TEST_POISON;
            r = fsp_template_read(&out, text.data, k + 1, &diag);
            assert_true(r == FSP_E_MISSING || r == FSP_E_TOO_FEW_POINTS);
            assert_true(out.pos[0][0][0] == TEST_POISON);
            cut++;
        }
    /* trailing garbage on the last line */
    copy = malloc(text.len + 8);
    assert_non_null(copy);
    memcpy(copy, text.data, text.len);
    memcpy(copy + text.len - 1, " junk\n", 6);
    assert_result(fsp_template_read(&out, copy, text.len + 5, &diag), FSP_E_SYNTAX, &diag);
    assert_int_equal(diag.line, lines);
    for (k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        out.pos[0][0][0] = TEST_POISON;
        assert_result(fsp_template_read(&out, bad[k].text, strlen(bad[k].text), &diag), bad[k].r, &diag);
        assert_int_equal(diag.line, bad[k].line);
        assert_true(out.pos[0][0][0] == TEST_POISON);
        m++;
    }
    assert_int_equal(m, sizeof bad / sizeof bad[0]);
    free(copy);
    free(crlf);
    tool_membuf_free(&text);
}

/* ---- the review's additions: the options, the data terms, the report ---- */

/* The plane x = w', y = -u', z = 0 at (u', w') = (u, w) + amp * shift(u, w): every normal is
 * (0, 0, 1), so only the positions tell the samples apart. */
static void make_flat_scan(fsp_scan *s, fsp_real amp)
{
    int g, h;
    fsp_scan_reset(s, ROWS, COLS);
    for (g = 0; g < ROWS; g++)
        for (h = 0; h < COLS; h++) {
            fsp_real u = g / 10.0, w = h / 10.0, d[2], *p = s->xyz[g * COLS + h];
            known_shift(u, w, amp, d);
            p[0] = w + d[1];
            p[1] = -(u + d[0]);
            p[2] = 0;
            s->valid[g * COLS + h] = 1;
        }
}

/* The rms, over the grid less a border of 10 samples, of the registered parameters' error
 * against pinned + amp * shift, and of the shift itself. */
static void shift_error(const fsp_params *p, fsp_real amp, double *err, double *size)
{
    double se = 0, s0 = 0;
    int g, h, n = 0;
    for (g = 10; g < ROWS - 10; g++)
        for (h = 10; h < COLS - 10; h++) {
            fsp_real d[2], u = g / 10.0, w = h / 10.0;
            const fsp_real *q = p->uw[g * COLS + h];
            known_shift(u, w, amp, d);
            se += (q[0] - u - d[0]) * (q[0] - u - d[0]) + (q[1] - w - d[1]) * (q[1] - w - d[1]);
            s0 += d[0] * d[0] + d[1] * d[1];
            n++;
        }
    *err = sqrt(se / n);
    *size = sqrt(s0 / n);
}

/* Each desc field beyond its range: FSP_E_RANGE naming the field, the parameters untouched. */
static void register_refuses_each_option_out_of_range_naming_it(void **state)
{
    static const struct {
        const char *field;
        int data, spans_u, spans_w, iterations;
        double smooth, max_shift, hold;
    } bad[] = {
        { "data", 3, 0, 0, 0, 0, 0, 0 },
        { "data", -1, 0, 0, 0, 0, 0, 0 },
        { "spans", 0, 5, 0, 0, 0, 0, 0 },
        { "spans", 0, 0, 7, 0, 0, 0, 0 },
        { "spans", 0, 10, 14, 0, 0, 0, 0 },
        { "spans", 0, -1, 7, 0, 0, 0, 0 },
        { "smooth", 0, 0, 0, 0, INFINITY, 0, 0 },
        { "smooth", 0, 0, 0, 0, NAN, 0, 0 },
        { "max_shift", 0, 0, 0, 0, 0, -0.5, 0 },
        { "max_shift", 0, 0, 0, 0, 0, NAN, 0 },
        { "max_shift", 0, 0, 0, 0, 0, INFINITY, 0 },
        { "hold", 0, 0, 0, 0, 0, 0, 3.5 },
        { "hold", 0, 0, 0, 0, 0, 0, NAN },
        { "hold", 0, 0, 0, 0, 0, 0, -INFINITY },
        { "iterations", 0, 0, 0, 101, 0, 0, 0 },
        { "iterations", 0, 0, 0, -1, 0, 0, 0 },
    };
    size_t k;
    (void)state;
    make_template(0);
    make_scan(&hscan, 0.2, 0);
    for (k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        fsp_register_desc desc;
        fsp_diag diag;
        memset(&desc, 0, sizeof desc);
        desc.data = (fsp_register_data)bad[k].data;
        desc.spans_u = bad[k].spans_u;
        desc.spans_w = bad[k].spans_w;
        desc.iterations = bad[k].iterations;
        desc.smooth = bad[k].smooth;
        desc.max_shift = bad[k].max_shift;
        desc.hold = bad[k].hold;
        params.rows = params.cols = -5;
        params.uw[0][0] = TEST_POISON;
        assert_result(fsp_param_register(&params, &hscan, &lm, &tpl, &desc, work, work_size, NULL, &diag),
                      FSP_E_RANGE, &diag);
        assert_string_equal(diag.field, bad[k].field);
        assert_int_equal(params.rows, -5);
        assert_true(params.uw[0][0] == TEST_POISON);
    }
    /* and the edges of each range are taken */
    {
        fsp_register_desc desc;
        memset(&desc, 0, sizeof desc);
        desc.data = FSP_REGISTER_BOTH;
        desc.spans_u = 10;
        desc.spans_w = 13;
        desc.hold = 3;
        desc.iterations = 1;
        assert_ok(fsp_param_register(&params, &hscan, &lm, &tpl, &desc, work, work_size, NULL, NULL), NULL);
    }
}

/* fsp_template_from_scan: parameters of another grid (whose uw would be read past their
 * end), a short, missing or misaligned workspace are refused, the template untouched. */
static void template_from_scan_refuses_other_parameters_and_a_short_workspace(void **state)
{
    static fsp_template out, poison;
    fsp_params other;
    fsp_diag diag;
    (void)state;
    make_scan(&tscan, 0, 0);
    assert_ok(fsp_param_pinned(&pinned, &tscan, &lm, NULL), NULL);
    other = pinned;
    other.rows = ROWS - 1;
    test_poison(&poison, sizeof poison);
    out = poison;
    assert_result(fsp_template_from_scan(&out, &tscan, &other, &lm, work, work_size, &diag), FSP_E_RANGE, &diag);
    assert_memory_equal(&out, &poison, sizeof out);
    other = pinned;
    other.cols = COLS + 1;
    assert_result(fsp_template_from_scan(&out, &tscan, &other, &lm, work, work_size, &diag), FSP_E_RANGE, &diag);
    assert_result(fsp_template_from_scan(&out, &tscan, &pinned, &lm, work, work_size - 1, &diag), FSP_E_BUFFER,
                  &diag);
    assert_result(fsp_template_from_scan(&out, &tscan, &pinned, &lm, NULL, work_size, &diag), FSP_E_BUFFER, &diag);
    /* a workspace of the full size, but not 8-byte aligned */
    {
        char *big = malloc(work_size + 8);
        assert_non_null(big);
        assert_result(fsp_template_from_scan(&out, &tscan, &pinned, &lm, big + 4, work_size, &diag), FSP_E_BUFFER,
                      &diag);
        free(big);
    }
    assert_memory_equal(&out, &poison, sizeof out);
}

/* hold < 0: no fade; the field is then removed at the four points by the bilinear
 * interpolant of what the penalty left there, so the samples at the points still keep
 * their Greville values exactly, while samples 0.3 knot spans from them (inside the
 * default hold of 0.5, where they would keep their pinned values) move. */
static void without_the_fade_the_four_points_still_keep_their_greville_values(void **state)
{
    fsp_register_desc desc;
    fsp_register_report rep;
    double near_move = 0;
    int f;
    (void)state;
    make_template(0);
    make_scan(&hscan, 0.6, 0);
    memset(&desc, 0, sizeof desc);
    desc.hold = -1;
    assert_ok(fsp_param_register(&params, &hscan, &lm, &tpl, &desc, work, work_size, &rep, NULL), NULL);
    assert_ok(fsp_param_pinned(&pinned, &hscan, &lm, NULL), NULL);
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        int i = (int)lm.row[f] * COLS + (int)lm.col[f], r, c, dg, dh;
        fsp_feature_cp((fsp_feature)f, &r, &c);
        assert_true(params.uw[i][0] == (fsp_real)(r - 1));
        assert_true(params.uw[i][1] == (fsp_real)(c - 1));
        for (dg = -3; dg <= 3; dg += 6)
            for (dh = -3; dh <= 3; dh += 6) {
                int j = i + dg * COLS + dh;
                near_move = fmax(near_move,
                                 hypot(params.uw[j][0] - pinned.uw[j][0], params.uw[j][1] - pinned.uw[j][1]));
            }
    }
    print_message("without the fade, samples 0.3 spans from the points move up to %.4f spans\n", near_move);
    assert_true(near_move > 1e-3);
}

/* On a flat face every normal is the same: the normals (the default) see no shift and
 * leave the pinned parameters as they are, while the positions recover it, and both
 * together too. The report's costs fall, over most of the lattice's nodes. */
static void positions_see_a_shift_of_a_flat_face_that_normals_cannot(void **state)
{
    static const fsp_register_data kinds[] = { FSP_REGISTER_NORMALS, FSP_REGISTER_POSITIONS, FSP_REGISTER_BOTH };
    int k;
    (void)state;
    make_flat_scan(&tscan, 0);
    assert_ok(fsp_param_pinned(&pinned, &tscan, &lm, NULL), NULL);
    assert_ok(fsp_template_from_scan(&tpl, &tscan, &pinned, &lm, work, work_size, NULL), NULL);
    make_flat_scan(&hscan, 0.3);
    for (k = 0; k < 3; k++) {
        fsp_register_desc desc;
        fsp_register_report rep;
        double err, size;
        memset(&desc, 0, sizeof desc);
        desc.data = kinds[k];
        test_poison(&rep, sizeof rep);
        assert_ok(fsp_param_register(&params, &hscan, &lm, &tpl, &desc, work, work_size, &rep, NULL), NULL);
        shift_error(&params, 0.3, &err, &size);
        {
            /* the report's shifts, measured again over the samples */
            double ss = 0, mx = 0;
            int i;
            for (i = 0; i < ROWS * COLS; i++) {
                double d2 = (params.uw[i][0] - pinned.uw[i][0]) * (params.uw[i][0] - pinned.uw[i][0]) +
                            (params.uw[i][1] - pinned.uw[i][1]) * (params.uw[i][1] - pinned.uw[i][1]);
                ss += d2;
                mx = fmax(mx, sqrt(d2));
            }
            assert_near(rep.rms_shift, sqrt(ss / (ROWS * COLS)), 1e-12);
            assert_near(rep.max_shift, mx, 1e-12);
        }
        print_message("data %d: shift rms %.4f, error %.4f, largest correction %.4f, cost %.3g -> %.3g, "
                      "%d nodes\n", k, size, err, rep.max_shift, rep.cost_before, rep.cost_after, rep.nodes);
        assert_true(size > 0.1);
        if (kinds[k] == FSP_REGISTER_NORMALS) {
            /* (what cost there is: nodes by the lattice's corners, whose template cell
             * reaches off the blurred skin) */
            assert_true(rep.max_shift < 1e-9);
            assert_near(rep.cost_after, rep.cost_before, 1e-15);
        } else {
            assert_true(err < 0.25 * size);
            assert_true(rep.cost_after < 0.5 * rep.cost_before);
            assert_true(rep.nodes > FSP_TEMPLATE_NU * FSP_TEMPLATE_NW / 2);
        }
    }
}

/* A rounder head with the same features (the template's surface on a bowl, its slope 0.4 at
 * the grid's sides): the bowl turns the normals linearly across the
 * face, which their blur over 2 knot spans takes away, so over the face (u 2..8, w 3..10)
 * the correction stays under 0.025 knot spans rms (0.0145 measured; 0.040 without the
 * high-pass; a known shift of 0.19 is recovered to 0.03 above). */
static void a_rounder_head_with_the_same_features_gets_little_correction(void **state)
{
    fsp_register_report rep;
    double ss = 0;
    int i, g, h, n = 0;
    (void)state;
    make_template(0);
    make_scan(&hscan, 0, 0);
    for (i = 0; i < ROWS * COLS; i++) {
        fsp_real *p = hscan.xyz[i];
        p[2] += 0.03 * ((p[0] - 6.5) * (p[0] - 6.5) + (p[1] + 5.5) * (p[1] + 5.5));
    }
    assert_ok(fsp_param_register(&params, &hscan, &lm, &tpl, NULL, work, work_size, &rep, NULL), NULL);
    assert_ok(fsp_param_pinned(&pinned, &hscan, &lm, NULL), NULL);
    for (g = 20; g <= 80; g++)
        for (h = 30; h <= 100; h++) {
            const fsp_real *a = params.uw[g * COLS + h], *b = pinned.uw[g * COLS + h];
            ss += (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]);
            n++;
        }
    print_message("a bowl under the same features: correction rms %.4f over the face, %.4f over the grid, "
                  "largest %.4f spans\n", sqrt(ss / n), rep.rms_shift, rep.max_shift);
    assert_true(sqrt(ss / n) < 0.025);
}

/* The reader stores a normal given within 1e-3 of unit length scaled to unit length. */
static void template_read_scales_normals_to_unit_length(void **state)
{
    static fsp_template back;
    tool_membuf text = { NULL, 0, 0 };
    char line[128];
    int i, j;
    (void)state;
    tool_membuf_sink(&text, "facespline-template 1\nlattice 51 66 0.2\n", 40);
    for (i = 0; i < FSP_TEMPLATE_NU; i++)
        for (j = 0; j < FSP_TEMPLATE_NW / 2; j++) {
            int n = sprintf(line, "node %d %d 0 0 0 %.17g 0 %.17g\n", i, j, 0.6 * 1.0008, 0.8 * 1.0008);
            tool_membuf_sink(&text, line, (size_t)n);
        }
    assert_ok(fsp_template_read(&back, text.data, text.len, NULL), NULL);
    assert_int_equal(back.valid[3][4], 1);
    assert_int_equal(back.valid[3][FSP_TEMPLATE_NW - 1], 0);
    assert_near(back.nrm[3][4][0], 0.6, 1e-15);
    assert_near(back.nrm[3][4][2], 0.8, 1e-15);
    assert_near(hypot(back.nrm[50][32][0], back.nrm[50][32][2]), 1.0, 1e-15);
    tool_membuf_free(&text);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(pinned_is_the_uniform_grid),
        cmocka_unit_test(the_template_itself_gets_no_correction),
        cmocka_unit_test(the_features_are_in_the_grids_up_frame),
        cmocka_unit_test(registration_recovers_a_known_parameter_shift),
        cmocka_unit_test(the_default_field_follows_a_shift_of_finer_detail),
        cmocka_unit_test(random_inputs_stay_monotone_with_the_points_exact),
        cmocka_unit_test(bad_input_is_refused_and_leaves_the_parameters),
        cmocka_unit_test(points_in_holes_take_the_nearest_skin),
        cmocka_unit_test(template_file_reads_back_and_refuses_bad_input),
        cmocka_unit_test(register_refuses_each_option_out_of_range_naming_it),
        cmocka_unit_test(template_from_scan_refuses_other_parameters_and_a_short_workspace),
        cmocka_unit_test(without_the_fade_the_four_points_still_keep_their_greville_values),
        cmocka_unit_test(positions_see_a_shift_of_a_flat_face_that_normals_cannot),
        cmocka_unit_test(a_rounder_head_with_the_same_features_gets_little_correction),
        cmocka_unit_test(template_read_scales_normals_to_unit_length),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
