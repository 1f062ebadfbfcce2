/* tests/test_fit.c — the least-squares fit: exact recovery, path agreement, missing
 * samples, planes, pinning, parameter correction, errors and failures. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

static fsp_scan scan;
static fsp_params params;
static fsp_mask truth, fitted, other;

static int sanitized(void)
{
    return getenv("FSP_SANITIZED") != NULL;
}

static void *workspace(const fsp_scan *s, size_t *size)
{
    *size = fsp_fit_workspace_size(s);
    return malloc(*size);
}

/* A random net for x y z; s t set to the values that reproduce the grid's texture
 * coordinates exactly (linear precision: cp = Greville abscissa / domain length). */
static void random_truth(fsp_mask *m, test_rng *rng)
{
    const fsp_real *ku = fsp_mask_knots_u(), *kw = fsp_mask_knots_w();
    int r, c, k;
    fsp_mask_init(m);
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++) {
            for (k = 0; k < 3; k++)
                m->cp[r][c][k] = test_rng_uniform(rng, -1, 1);
            m->cp[r][c][3] = fsp_bspline_greville(kw, 4, c) / FSP_MASK_WMAX;
            m->cp[r][c][4] = fsp_bspline_greville(ku, 4, r) / FSP_MASK_UMAX;
        }
}

/* Samples `m` at the parameters `p` into the grid. */
static void sample(fsp_scan *s, const fsp_mask *m, const fsp_params *p, int rows, int cols)
{
    int i;
    fsp_scan_reset(s, rows, cols);
    for (i = 0; i < rows * cols; i++) {
        fsp_real pt[FSP_MASK_DIM];
        fsp_mask_eval(m, p->uw[i][0], p->uw[i][1], pt, NULL, NULL);
        memcpy(s->xyz[i], pt, sizeof s->xyz[i]);
        s->valid[i] = 1;
    }
}

static fsp_real max_cp_difference(const fsp_mask *a, const fsp_mask *b)
{
    fsp_real mx = 0;
    int r, c, k;
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++)
            for (k = 0; k < FSP_MASK_DIM; k++)
                if (fabs(a->cp[r][c][k] - b->cp[r][c][k]) > mx)
                    mx = fabs(a->cp[r][c][k] - b->cp[r][c][k]);
    return mx;
}

/* A fit with smoothness λ = `smooth` (0: the default, FSP_FIT_SMOOTH_NONE: none). */
static fsp_result fit_smooth(fsp_mask *m, const fsp_scan *s, const fsp_params *p, fsp_fit_path path,
                             fsp_real smooth, int corrections, fsp_fit_report *rep, fsp_diag *d)
{
    fsp_fit_desc desc;
    size_t size;
    void *work = workspace(s, &size);
    fsp_result r;
    memset(&desc, 0, sizeof desc);
    desc.path = path;
    desc.corrections = corrections;
    desc.smooth = smooth;
    r = fsp_fit_grid(m, s, p, &desc, work, size, rep, d);
    free(work);
    return r;
}

/* The library's defaults. */
static fsp_result fit(fsp_mask *m, const fsp_scan *s, const fsp_params *p, fsp_fit_path path,
                      int corrections, fsp_fit_report *rep, fsp_diag *d)
{
    return fit_smooth(m, s, p, path, 0, corrections, rep, d);
}

/* The plain least-squares fit, without the smoothness term. */
static fsp_result fit_plain(fsp_mask *m, const fsp_scan *s, const fsp_params *p, fsp_fit_path path,
                            int corrections, fsp_fit_report *rep, fsp_diag *d)
{
    return fit_smooth(m, s, p, path, FSP_FIT_SMOOTH_NONE, corrections, rep, d);
}

static void fit_recovers_a_random_spline_from_200x200_samples_on_both_paths(void **state)
{
    test_rng rng = { 21 };
    fsp_fit_report rep;
    fsp_diag d;
    (void)state;
    random_truth(&truth, &rng);
    fsp_scan_reset(&scan, 200, 200);
    fsp_param_equidistant(&params, &scan);
    sample(&scan, &truth, &params, 200, 200);

    test_poison(&fitted.cp, sizeof fitted.cp);
    assert_ok(fit_plain(&fitted, &scan, &params, FSP_FIT_SEPARABLE, 0, &rep, &d), &d);
    assert_int_equal(rep.path, FSP_FIT_SEPARABLE);
    assert_int_equal(rep.points, 40000);
    assert_true(max_cp_difference(&fitted, &truth) < 1e-10);
    assert_true(rep.errors.rms < 1e-10);

    test_poison(&fitted.cp, sizeof fitted.cp);
    assert_ok(fit_plain(&fitted, &scan, &params, FSP_FIT_GENERAL, 0, &rep, &d), &d);
    assert_int_equal(rep.path, FSP_FIT_GENERAL);
    assert_true(max_cp_difference(&fitted, &truth) < 1e-10);
}

static void separable_and_general_paths_agree_on_the_synthetic_face(void **state)
{
    fsp_diag d;
    (void)state;
    assert_ok(fsp_synth_face(&scan, NULL, NULL), NULL);
    assert_ok(fsp_param_chord(&params, &scan), NULL);
    fsp_mask_init(&fitted);
    fsp_mask_init(&other);
    assert_ok(fit_plain(&fitted, &scan, &params, FSP_FIT_SEPARABLE, 0, NULL, &d), &d);
    assert_ok(fit_plain(&other, &scan, &params, FSP_FIT_GENERAL, 0, NULL, &d), &d);
    assert_true(max_cp_difference(&fitted, &other) < 1e-9);
}

static void general_path_recovers_an_exact_spline_with_ten_percent_missing(void **state)
{
    test_rng rng = { 22 };
    fsp_fit_report rep;
    fsp_diag d;
    int i, dropped = 0;
    (void)state;
    random_truth(&truth, &rng);
    fsp_scan_reset(&scan, 200, 200);
    fsp_param_equidistant(&params, &scan);
    sample(&scan, &truth, &params, 200, 200);
    for (i = 0; i < 40000; i++)
        if (test_rng_uniform(&rng, 0, 1) < 0.1) {
            scan.valid[i] = 0;
            scan.xyz[i][0] = 1e30; /* garbage that must not be read */
            dropped++;
        }
    assert_true(dropped > 3500 && dropped < 4500);
    assert_ok(fit_plain(&fitted, &scan, &params, FSP_FIT_AUTO, 0, &rep, &d), &d);
    assert_int_equal(rep.path, FSP_FIT_GENERAL);
    assert_int_equal(rep.points, 40000 - dropped);
    assert_true(max_cp_difference(&fitted, &truth) < 1e-10);
    /* The separable path does not apply to an incomplete grid. */
    assert_result(fit(&fitted, &scan, &params, FSP_FIT_SEPARABLE, 0, NULL, &d), FSP_E_UNSUPPORTED, &d);
}

static void fitted_surface_of_a_plane_is_that_plane(void **state)
{
    /* z = 0.3 x - 0.2 y + 1 sampled on a curved grid: every fitted control point (and so
     * every surface point, by the convex hull property) lies on the plane. */
    fsp_diag d;
    int g, h, r, c;
    (void)state;
    fsp_scan_reset(&scan, 50, 70);
    for (g = 0; g < 50; g++)
        for (h = 0; h < 70; h++) {
            int i = g * 70 + h;
            fsp_real x = h * 0.01 + 0.002 * g * g * 0.01, y = -g * 0.012 + 0.0003 * h;
            scan.xyz[i][0] = x;
            scan.xyz[i][1] = y;
            scan.xyz[i][2] = 0.3 * x - 0.2 * y + 1;
            scan.valid[i] = 1;
        }
    assert_ok(fsp_param_chord(&params, &scan), NULL);
    assert_ok(fit(&fitted, &scan, &params, FSP_FIT_AUTO, 0, NULL, &d), &d);
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++) {
            const fsp_real *p = fitted.cp[r][c];
            assert_near(p[2], 0.3 * p[0] - 0.2 * p[1] + 1, 1e-12);
        }
}

static fsp_real dist3(const fsp_real *a, const fsp_real *b)
{
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                (a[2] - b[2]) * (a[2] - b[2]));
}

/* The synthetic face in `scan`, its landmarks, the true 3-D features (the analytic
 * surface at the landmarks) and their eye distance. */
static fsp_real synth_face_features(fsp_scan *s, fsp_landmarks *lm,
                                    fsp_real feat[FSP_FEATURE_COUNT][3])
{
    int f;
    assert_ok(fsp_synth_face(s, lm, NULL), NULL);
    for (f = 0; f < FSP_FEATURE_COUNT; f++)
        fsp_synth_point(fsp_synth_row_y(s->rows, lm->row[f]),
                        fsp_synth_col_theta(s->cols, lm->col[f]), feat[f]);
    return dist3(feat[FSP_RIGHT_EYE], feat[FSP_LEFT_EYE]);
}

static void pinned_parameters_put_the_features_at_their_control_points(void **state)
{
    /* The analytic face gives the landmark positions independently of the grid. */
    fsp_landmarks lm;
    fsp_real feat[FSP_FEATURE_COUNT][3], eye_dist;
    fsp_diag d;
    int f;
    (void)state;
    eye_dist = synth_face_features(&scan, &lm, feat);
    assert_ok(fsp_param_pinned(&params, &scan, &lm, &d), &d);
    assert_ok(fit(&fitted, &scan, &params, FSP_FIT_AUTO, 0, NULL, &d), &d);
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        int r, c;
        fsp_real p[FSP_MASK_DIM];
        fsp_feature_cp((fsp_feature)f, &r, &c);
        fsp_mask_eval(&fitted, (fsp_real)(r - 1), (fsp_real)(c - 1), p, NULL, NULL);
        print_message("%s: %.2f %% of the eye distance\n", fsp_feature_name((fsp_feature)f),
                      100 * dist3(p, feat[f]) / eye_dist);
        assert_true(dist3(p, feat[f]) < 0.03 * eye_dist);
    }
    /* Equidistant parameters do not pin: at least one feature is far from its point. */
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    assert_ok(fit(&other, &scan, &params, FSP_FIT_AUTO, 0, NULL, &d), &d);
    {
        fsp_real worst = 0, p[FSP_MASK_DIM];
        for (f = 0; f < FSP_FEATURE_COUNT; f++) {
            int r, c;
            fsp_feature_cp((fsp_feature)f, &r, &c);
            fsp_mask_eval(&other, (fsp_real)(r - 1), (fsp_real)(c - 1), p, NULL, NULL);
            if (dist3(p, feat[f]) > worst)
                worst = dist3(p, feat[f]);
        }
        assert_true(worst > 0.05 * eye_dist);
    }
}

static void parameter_correction_lowers_the_closest_point_error(void **state)
{
    fsp_fit_report rep;
    fsp_synth_desc sd = { 60, 60, 1, 0, 0 };
    fsp_diag d;
    int k;
    (void)state;
    if (!sanitized()) {
        sd.rows = 120;
        sd.cols = 120;
    }
    assert_ok(fsp_synth_face(&scan, NULL, &sd), NULL);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    assert_ok(fit(&fitted, &scan, &params, FSP_FIT_AUTO, 3, &rep, &d), &d);
    assert_int_equal(rep.corrections, 3);
    for (k = 1; k <= 3; k++)
        print_message("round %d: rms_closest %.6g -> %.6g\n", k, rep.round[k - 1].rms_closest,
                      rep.round[k].rms_closest);
    assert_true(rep.round[3].rms_closest < rep.round[0].rms_closest);
    assert_true(rep.round[1].rms_closest < rep.round[0].rms_closest);
    assert_near(rep.errors.rms_closest, rep.round[3].rms_closest, 0);
    /* Closest-point distances never exceed the distances at the assigned parameters. */
    for (k = 0; k <= 3; k++)
        assert_true(rep.round[k].rms_closest <= rep.round[k].rms + 1e-15);
}

static void projection_finds_a_point_offset_along_the_normal(void **state)
{
    /* A point at distance 1 mm along the unit normal of a smooth surface projects back to
     * the foot point, at distance 1 mm. */
    test_rng rng = { 23 };
    fsp_surface s;
    int r, c, trial;
    (void)state;
    fsp_mask_init(&truth);
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++) {
            truth.cp[r][c][0] = 0.01 * c;
            truth.cp[r][c][1] = -0.01 * r;
            truth.cp[r][c][2] = 0.02 * sin(0.3 * c) * cos(0.25 * r);
        }
    fsp_mask_surface(&truth, &s);
    for (trial = 0; trial < 50; trial++) {
        fsp_real u0 = test_rng_uniform(&rng, 1, 9), w0 = test_rng_uniform(&rng, 1, 12);
        fsp_real p[FSP_MASK_DIM], n[3], q[3], u, w, dist;
        fsp_mask_eval(&truth, u0, w0, p, NULL, NULL);
        assert_true(fsp_surface_normal(&s, u0, w0, n));
        q[0] = p[0] + 0.001 * n[0];
        q[1] = p[1] + 0.001 * n[1];
        q[2] = p[2] + 0.001 * n[2];
        u = u0 + test_rng_uniform(&rng, -0.3, 0.3);
        w = w0 + test_rng_uniform(&rng, -0.3, 0.3);
        dist = fsp_fit_project(&truth, q, &u, &w);
        assert_near(dist, 0.001, 1e-10);
        assert_near(u, u0, 1e-6);
        assert_near(w, w0, 1e-6);
    }
}

static void an_empty_knot_span_is_an_error_naming_the_span(void **state)
{
    fsp_diag d;
    int i;
    (void)state;
    assert_ok(fsp_synth_face(&scan, NULL, NULL), NULL);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    /* Squeeze u into [0, 2] U [3, 10]: the span [2, 3) holds nothing. */
    for (i = 0; i < scan.rows * scan.cols; i++) {
        fsp_real u = params.uw[i][0];
        params.uw[i][0] = u < 2.5 ? u * 0.8 : 3 + (u - 2.5) * 7 / 7.5;
    }
    params.separable = 0;
    fsp_mask_init(&fitted);
    fitted.cp[3][3][0] = 42;
    assert_result(fit_plain(&fitted, &scan, &params, FSP_FIT_AUTO, 0, NULL, &d), FSP_E_TOO_FEW_POINTS, &d);
    assert_string_equal(d.field, "u span");
    assert_non_null(strstr(d.message, "[2, 3)"));
    assert_near(fitted.cp[3][3][0], 42, 0); /* left as it was */
}

static void an_undetermined_control_point_is_singular_and_named(void **state)
{
    /* Drop every sample of one grid cell neighbourhood so that the corner control point
     * (0, 0) has no data in its support: it is then undetermined. */
    fsp_diag d;
    int g, h;
    (void)state;
    assert_ok(fsp_synth_face(&scan, NULL, NULL), NULL);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    for (g = 0; g < scan.rows; g++)
        for (h = 0; h < scan.cols; h++)
            if (params.uw[g * scan.cols + h][0] < 1.0 && params.uw[g * scan.cols + h][1] < 1.0)
                scan.valid[g * scan.cols + h] = 0;
    /* Spans still hold data (other columns), but N_00 is zero on every remaining sample. */
    assert_result(fit_plain(&fitted, &scan, &params, FSP_FIT_AUTO, 0, NULL, &d), FSP_E_SINGULAR, &d);
    assert_string_equal(d.field, "cp");
    assert_non_null(strstr(d.message, "(0, 0)"));
}

static void weights_of_zero_act_as_missing_samples(void **state)
{
    size_t size;
    void *work;
    float *wts;
    fsp_fit_desc desc;
    fsp_diag d;
    int i, n;
    (void)state;
    assert_ok(fsp_synth_face(&scan, NULL, NULL), NULL);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    n = scan.rows * scan.cols;
    wts = malloc(sizeof *wts * (size_t)n);
    for (i = 0; i < n; i++)
        wts[i] = (i % 7 == 3) ? 0.0f : 1.0f;
    work = workspace(&scan, &size);
    memset(&desc, 0, sizeof desc);
    desc.weights = wts;
    assert_ok(fsp_fit_grid(&fitted, &scan, &params, &desc, work, size, NULL, &d), &d);
    for (i = 0; i < n; i++)
        if (i % 7 == 3)
            scan.valid[i] = 0;
    assert_ok(fsp_fit_grid(&other, &scan, &params, NULL, work, size, NULL, &d), &d);
    assert_true(max_cp_difference(&fitted, &other) < 1e-12);
    wts[5] = -1.0f;
    assert_result(fsp_fit_grid(&fitted, &scan, &params, &desc, work, size, NULL, &d), FSP_E_RANGE, &d);
    assert_string_equal(d.field, "weight");
    free(wts);
    free(work);
}

static void a_small_or_misaligned_workspace_is_refused(void **state)
{
    size_t size;
    char *work;
    fsp_diag d;
    (void)state;
    assert_ok(fsp_synth_face(&scan, NULL, NULL), NULL);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    work = workspace(&scan, &size);
    assert_result(fsp_fit_grid(&fitted, &scan, &params, NULL, work, size - 1, NULL, &d), FSP_E_BUFFER, &d);
    free(work);
    work = malloc(size + 16);
    assert_result(fsp_fit_grid(&fitted, &scan, &params, NULL, work + 4, size, NULL, &d), FSP_E_BUFFER, &d);
    free(work);
}

static void errors_of_a_mask_against_its_own_samples_are_zero(void **state)
{
    test_rng rng = { 24 };
    fsp_fit_errors e;
    (void)state;
    random_truth(&truth, &rng);
    fsp_scan_reset(&scan, 30, 40);
    fsp_param_equidistant(&params, &scan);
    sample(&scan, &truth, &params, 30, 40);
    fsp_fit_errors_compute(&e, &truth, &scan, &params, 0);
    assert_near(e.rms, 0, 1e-15);
    assert_near(e.max_closest, 0, 1e-15);
    /* Shift every sample by 1 along x: rms at the parameters is exactly 1. */
    {
        int i;
        for (i = 0; i < 30 * 40; i++)
            scan.xyz[i][0] += 1.0;
    }
    fsp_fit_errors_compute(&e, &truth, &scan, &params, 1);
    assert_near(e.rms, 1.0, 1e-12);
    assert_near(e.max, 1.0, 1e-12);
}


/* The centred uniform cubic B-spline of unit knot spacing (support [-2, 2]), from its
 * closed form rather than Cox–de Boor. */
static fsp_real cubic_bspline(fsp_real t)
{
    t = fabs(t);
    if (t < 1)
        return 2.0 / 3.0 - t * t + t * t * t / 2;
    if (t < 2)
        return (2 - t) * (2 - t) * (2 - t) / 6;
    return 0;
}

/* The distance of q to the mask's refined surface over the parameter box `box`
 * {u0, u1, w0, w1}, by brute force: fsp_mask_eval on a grid of step 0.05 (a twentieth of
 * the narrowest feature here, a level-1 overlay's B-spline), then six grids of 21 x 21
 * around the best point, each a tenth as wide as the last. No Newton steps. */
/* Keeps (u, w) in (*bu, *bw) when the refined surface there is nearer q than *best. */
static void nearer(const fsp_mask *m, const fsp_real q[3], fsp_real u, fsp_real w, fsp_real *best,
                   fsp_real *bu, fsp_real *bw)
{
    fsp_real pt[FSP_MASK_DIM], d;
    fsp_mask_eval(m, u, w, pt, NULL, NULL);
    d = (pt[0] - q[0]) * (pt[0] - q[0]) + (pt[1] - q[1]) * (pt[1] - q[1]) + (pt[2] - q[2]) * (pt[2] - q[2]);
    if (d < *best) {
        *best = d;
        *bu = u;
        *bw = w;
    }
}

static fsp_real brute_distance(const fsp_mask *m, const fsp_real q[3], const fsp_real box[4])
{
    fsp_real best = HUGE_VAL, bu = box[0], bw = box[2], half = 0.05;
    fsp_real u, w;
    int level, a, b;
    for (u = box[0]; u <= box[1] + 1e-9; u += 0.05)
        for (w = box[2]; w <= box[3] + 1e-9; w += 0.05)
            nearer(m, q, u, w, &best, &bu, &bw);
    for (level = 0; level < 6; level++, half /= 10) {
        fsp_real cu = bu, cw = bw;
        for (a = -10; a <= 10; a++)
            for (b = -10; b <= 10; b++)
                nearer(m, q, cu + a * half / 10, cw + b * half / 10, &best, &bu, &bw);
    }
    return sqrt(best);
}

static void errors_of_a_refined_mask_measure_an_overlay_bump_on_a_plane(void **state)
{
    /* The base is the plane z = 0 with x = w, y = -u (linear precision), so the frame of
     * refine.h is e1 = -y, e2 = x, n = z everywhere. The mouth overlay (level 1, knot
     * spacing h = 1/2) gets one offset: 0.3 along n at free control point (2, 7), Greville
     * point (7, 7.5). The refined surface is then z = 0.3 B((u - 7) / h) B((w - 7.5) / h)
     * with B the unit cubic B-spline. The samples lie on the plane at their parameters, so
     * the error there is that bump's height; the closest-point figures are checked
     * against a brute-force search of fsp_mask_eval. */
    const fsp_real *ku = fsp_mask_knots_u(), *kw = fsp_mask_knots_w();
    const fsp_real box[4] = { 5.5, 8.5, 6.0, 9.0 };
    int rect[4], r, c, i, rows = 7, cols = 7;
    fsp_real sum = 0, mx = 0, sumb = 0, mxb = 0;
    fsp_fit_errors e, base;
    fsp_mask plain;
    fsp_diag d;
    (void)state;
    fsp_mask_init(&truth);
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++) {
            truth.cp[r][c][0] = fsp_bspline_greville(kw, 4, c);
            truth.cp[r][c][1] = -fsp_bspline_greville(ku, 4, r);
        }
    plain = truth;
    assert_true(fsp_refine_region_rect("mouth", 1, rect));
    assert_ok(fsp_refine_add(&truth, "mouth", 1, rect, &d), &d);
    assert_int_equal(truth.overlays[0].cols, 11);
    truth.ocp[2 * 11 + 7][2] = 0.3;
    fsp_scan_reset(&scan, rows, cols);
    params.rows = rows;
    params.cols = cols;
    for (r = 0; r < rows; r++)
        for (c = 0; c < cols; c++) {
            fsp_real u = 6.2 + 1.6 * r / (rows - 1), w = 6.7 + 1.6 * c / (cols - 1), h;
            fsp_real q[3], dist;
            i = r * cols + c;
            params.uw[i][0] = u;
            params.uw[i][1] = w;
            q[0] = w;
            q[1] = -u;
            q[2] = 0;
            memcpy(scan.xyz[i], q, sizeof q);
            scan.valid[i] = 1;
            h = 0.3 * cubic_bspline((u - 7) / 0.5) * cubic_bspline((w - 7.5) / 0.5);
            sum += h * h;
            mx = h > mx ? h : mx;
            dist = brute_distance(&truth, q, box);
            sumb += dist * dist;
            mxb = dist > mxb ? dist : mxb;
        }
    fsp_fit_errors_compute(&e, &truth, &scan, &params, 0);
    assert_near(mx, 0.3 * (2.0 / 3.0) * (2.0 / 3.0), 1e-15); /* the sample at the Greville point */
    assert_near(e.rms, sqrt(sum / (rows * cols)), 1e-12);
    assert_near(e.max, mx, 1e-12);
    assert_true(e.rms_closest < e.rms);
    assert_near(e.rms_closest, sqrt(sumb / (rows * cols)), 1e-8);
    assert_near(e.max_closest, mxb, 1e-8);
    /* the base alone: the samples lie on it */
    fsp_fit_errors_compute(&base, &plain, &scan, &params, 0);
    assert_near(base.rms, 0, 1e-13);
    assert_near(base.max_closest, 0, 1e-13);
}

static void errors_of_a_refined_mask_against_its_own_samples_are_zero_and_its_bases_are_not(void **state)
{
    /* A curved random base with random offsets on all four shipped overlays, sampled
     * through fsp_mask_eval (the refined surface) at a 60 x 70 grid of parameters. */
    static const char *const names[2] = { "mouth", "eyes" };
    test_rng rng = { 31 };
    fsp_fit_errors e, base;
    fsp_mask plain;
    fsp_diag d;
    int level, k, rect[4], i;
    fsp_real q[FSP_MASK_DIM], u, w, dist, box[4];
    (void)state;
    random_truth(&truth, &rng);
    for (level = 1; level <= 2; level++)
        for (k = 0; k < 2; k++) {
            assert_true(fsp_refine_region_rect(names[k], level, rect));
            assert_ok(fsp_refine_add(&truth, names[k], level, rect, &d), &d);
        }
    for (i = 0; i < fsp_refine_cp_count(&truth); i++)
        for (k = 0; k < 3; k++)
            truth.ocp[i][k] = test_rng_uniform(&rng, -0.1, 0.1);
    plain = truth;
    fsp_refine_clear(&plain);
    fsp_scan_reset(&scan, 60, 70);
    fsp_param_equidistant(&params, &scan);
    sample(&scan, &truth, &params, 60, 70);
    fsp_fit_errors_compute(&e, &truth, &scan, &params, 0);
    assert_near(e.rms, 0, 1e-14);
    assert_near(e.max_closest, 0, 1e-14);
    fsp_fit_errors_compute(&base, &plain, &scan, &params, 0);
    assert_true(base.rms > 0.01);
    assert_true(base.rms_closest > 0.001);
    /* fsp_fit_project finds the refined surface too: a point 0.001 off it, inside the
     * mouth's level-2 overlay, started 0.2 away in parameters. */
    fsp_mask_eval(&truth, 7.1, 6.3, q, NULL, NULL);
    q[2] += 0.001;
    box[0] = 6.6;
    box[1] = 7.6;
    box[2] = 5.8;
    box[3] = 6.8;
    u = 7.3;
    w = 6.1;
    dist = fsp_fit_project(&truth, q, &u, &w);
    assert_near(dist, brute_distance(&truth, q, box), 1e-9);
    assert_true(dist < 0.001 + 1e-12);
}


/* Bilinear interpolation of the grid's samples at fractional (row, col). */
static void grid_point(const fsp_scan *s, fsp_real row, fsp_real col, fsp_real out[3])
{
    int g = (int)row, h = (int)col, k;
    fsp_real a = row - g, b = col - h;
    for (k = 0; k < 3; k++)
        out[k] = (1 - a) * ((1 - b) * s->xyz[g * s->cols + h][k] + b * s->xyz[g * s->cols + h + 1][k]) +
                 a * ((1 - b) * s->xyz[(g + 1) * s->cols + h][k] + b * s->xyz[(g + 1) * s->cols + h + 1][k]);
}

static char *read_repo_file(const char *path, size_t *len)
{
    char alt[512];
    char *buf = test_read_file(path, len);
    if (!buf) {
        snprintf(alt, sizeof alt, "../%s", path);
        buf = test_read_file(alt, len);
    }
    return buf;
}

static void pinned_fit_of_fran_puts_the_control_points_on_her_features(void **state)
{
    /* Fran, a real Cyberware scan shipped in data/fran: imported onto its own 49 x 45
     * grid, fitted with the landmarks picked by eye. The surface at the Greville values
     * of the four characteristic control points lies near the scan at the landmarks. */
    size_t len;
    char *vtk = read_repo_file("data/fran/fran_cut.vtk", &len), *lmtext;
    fsp_mesh m;
    fsp_cylinder_desc cd;
    fsp_landmarks lm;
    fsp_real feat[FSP_FEATURE_COUNT][3], eye;
    fsp_diag d;
    fsp_fit_report rep;
    int f;
    (void)state;
    assert_non_null(vtk);
    memset(&m, 0, sizeof m);
    assert_ok(fsp_mesh_read_vtk(&m, vtk, len, &d), &d);
    m.max_vertices = m.nvertices;
    m.max_triangles = m.ntriangles;
    m.positions = malloc(sizeof *m.positions * (size_t)m.nvertices);
    m.triangles = malloc(sizeof *m.triangles * (size_t)m.ntriangles);
    assert_ok(fsp_mesh_read_vtk(&m, vtk, len, &d), &d);
    memset(&cd, 0, sizeof cd);
    cd.rows = 49;
    cd.cols = 45;
    assert_ok(fsp_scan_from_mesh(&scan, NULL, &m, &cd, &d), &d);
    lmtext = read_repo_file("data/fran/fran.fsl", &len);
    assert_non_null(lmtext);
    assert_ok(fsp_landmarks_read(&lm, lmtext, len, &d), &d);
    for (f = 0; f < FSP_FEATURE_COUNT; f++)
        grid_point(&scan, lm.row[f], lm.col[f], feat[f]);
    eye = dist3(feat[FSP_RIGHT_EYE], feat[FSP_LEFT_EYE]);
    print_message("Fran: eye distance %.1f mm\n", 1e3 * eye);
    assert_true(eye > 0.04 && eye < 0.08); /* a human face */
    assert_ok(fsp_param_pinned(&params, &scan, &lm, &d), &d);
    assert_ok(fit(&fitted, &scan, &params, FSP_FIT_AUTO, 0, &rep, &d), &d);
    print_message("Fran pinned: rms %.2f mm, rms_closest %.2f mm\n", 1e3 * rep.errors.rms,
                  1e3 * rep.errors.rms_closest);
    /* The equidistant fit, whose characteristic control points are not pinned, is the
     * baseline: pinning must bring each feature at least three times closer, and within
     * 6 % of the eye distance (the coarse net smooths the eye sockets of a real face). */
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    assert_ok(fit(&other, &scan, &params, FSP_FIT_AUTO, 0, NULL, &d), &d);
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        int r, c;
        fsp_real p[FSP_MASK_DIM], q[FSP_MASK_DIM], dp, dq;
        fsp_feature_cp((fsp_feature)f, &r, &c);
        fsp_mask_eval(&fitted, (fsp_real)(r - 1), (fsp_real)(c - 1), p, NULL, NULL);
        fsp_mask_eval(&other, (fsp_real)(r - 1), (fsp_real)(c - 1), q, NULL, NULL);
        dp = dist3(p, feat[f]) / eye;
        dq = dist3(q, feat[f]) / eye;
        print_message("  %s: pinned %.1f %%, equidistant %.1f %% of the eye distance\n",
                      fsp_feature_name((fsp_feature)f), 100 * dp, 100 * dq);
        assert_true(dp < 0.06);
        assert_true(3 * dp < dq);
    }
    /* Pinned with the default three correction rounds: the held features stay within
     * 6 % of the eye distance while the closest-point error falls. */
    assert_ok(fsp_param_pinned(&params, &scan, &lm, &d), &d);
    assert_ok(fit(&other, &scan, &params, FSP_FIT_AUTO, 3, &rep, &d), &d);
    print_message("Fran pinned + 3 corrections: rms %.2f mm, rms_closest %.2f mm\n", 1e3 * rep.errors.rms,
                  1e3 * rep.errors.rms_closest);
    assert_true(rep.round[3].rms_closest < 0.8 * rep.round[0].rms_closest);
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        int r, c;
        fsp_real p[FSP_MASK_DIM];
        fsp_feature_cp((fsp_feature)f, &r, &c);
        fsp_mask_eval(&other, (fsp_real)(r - 1), (fsp_real)(c - 1), p, NULL, NULL);
        print_message("  %s: pinned + 3 corrections %.1f %% of the eye distance\n",
                      fsp_feature_name((fsp_feature)f), 100 * dist3(p, feat[f]) / eye);
        assert_true(dist3(p, feat[f]) < 0.06 * eye);
    }
    free(m.positions);
    free(m.triangles);
    free(vtk);
    free(lmtext);
}


/* ---- the smoothness term ---- */

/* rms over the samples of the distance between the surfaces of two masks. */
static fsp_real surface_rms_difference(const fsp_mask *a, const fsp_mask *b, const fsp_params *p)
{
    fsp_real sum = 0, pa[FSP_MASK_DIM], pb[FSP_MASK_DIM];
    int i, n = p->rows * p->cols;
    for (i = 0; i < n; i++) {
        fsp_mask_eval(a, p->uw[i][0], p->uw[i][1], pa, NULL, NULL);
        fsp_mask_eval(b, p->uw[i][0], p->uw[i][1], pb, NULL, NULL);
        sum += dist3(pa, pb) * dist3(pa, pb);
    }
    return sqrt(sum / n);
}

static void auto_smoothing_s_lambda_changes_the_complete_synthetic_face_far_less_than_its_rms(void **state)
{
    /* The λ auto uses where the data do not decide, given on a grid where they do: the
     * surface moves, but by far less than the fit's own error. */
    fsp_fit_report rep;
    fsp_diag d;
    fsp_real change;
    (void)state;
    assert_ok(fsp_synth_face(&scan, NULL, NULL), NULL);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    assert_ok(fit_plain(&other, &scan, &params, FSP_FIT_AUTO, 0, &rep, &d), &d);
    assert_ok(fit_smooth(&fitted, &scan, &params, FSP_FIT_AUTO, FSP_FIT_SMOOTH_DEFAULT, 0, NULL, &d), &d);
    change = surface_rms_difference(&fitted, &other, &params);
    print_message("lambda %g: the surface moves by %.3g mm rms; the fit's rms is %.3g mm\n",
                  FSP_FIT_SMOOTH_DEFAULT, 1e3 * change, 1e3 * rep.errors.rms);
    assert_true(change > 0); /* the term is on */
    assert_true(change < 0.02 * rep.errors.rms);
}

static void separable_and_general_paths_agree_with_smoothing(void **state)
{
    fsp_fit_report rs, rg;
    fsp_diag d;
    (void)state;
    assert_ok(fsp_synth_face(&scan, NULL, NULL), NULL);
    assert_ok(fsp_param_chord(&params, &scan), NULL);
    assert_ok(fit_smooth(&fitted, &scan, &params, FSP_FIT_SEPARABLE, 0.01, 0, &rs, &d), &d);
    assert_ok(fit_smooth(&other, &scan, &params, FSP_FIT_GENERAL, 0.01, 0, &rg, &d), &d);
    assert_int_equal(rs.path, FSP_FIT_SEPARABLE);
    assert_int_equal(rg.path, FSP_FIT_GENERAL);
    assert_true(max_cp_difference(&fitted, &other) < 1e-9);
    /* and λ = 0.01 really smooths: the plain fit differs */
    assert_ok(fit_plain(&other, &scan, &params, FSP_FIT_SEPARABLE, 0, NULL, &d), &d);
    assert_true(max_cp_difference(&fitted, &other) > 1e-6);
}

/* Removes every sample whose parameters lie in the support (3, 7) x (5, 9) of control
 * point (6, 8): u from knot 6 to knot 10, w from knot 8 to knot 12. */
static int hole_over_cp_6_8(fsp_scan *s, const fsp_params *p)
{
    int i, n = 0;
    for (i = 0; i < s->rows * s->cols; i++)
        if (p->uw[i][0] > 3 && p->uw[i][0] < 7 && p->uw[i][1] > 5 && p->uw[i][1] < 9) {
            s->valid[i] = 0;
            s->xyz[i][0] = 1e30; /* must not be read */
            n++;
        }
    return n;
}

static void a_hole_over_a_control_points_support_fits_with_smoothing_and_fails_without(void **state)
{
    /* A cylinder of radius 0.1 m, 120 degrees of it, with a hole over the whole support
     * of cp (6, 8): the plain fit cannot place that control point; with the default
     * smoothness term the surface across the hole continues the cylinder's curvature.
     * Bound: 1 % of the sagitta of the hole's arc, the error a flat fill would make. */
    const fsp_real radius = 0.1, span = 2.0944; /* 120 degrees */
    fsp_fit_report rep;
    fsp_diag d;
    fsp_real worst = 0, sagitta, theta_hole = span * 4.0 / 13.0;
    int i, g, h, rows = 150, cols = 160;
    (void)state;
    fsp_scan_reset(&scan, rows, cols);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    for (g = 0; g < rows; g++)
        for (h = 0; h < cols; h++) {
            fsp_real th = span * ((fsp_real)h / (cols - 1) - 0.5);
            i = g * cols + h;
            scan.xyz[i][0] = radius * sin(th);
            scan.xyz[i][1] = -0.15 * g / (rows - 1);
            scan.xyz[i][2] = radius * cos(th);
            scan.valid[i] = 1;
        }
    assert_true(hole_over_cp_6_8(&scan, &params) > 1000);
    assert_result(fit_plain(&fitted, &scan, &params, FSP_FIT_AUTO, 0, NULL, &d), FSP_E_SINGULAR, &d);
    assert_string_equal(d.field, "cp");
    assert_non_null(strstr(d.message, "(6, 8)"));
    test_poison(&fitted.cp, sizeof fitted.cp);
    assert_ok(fit(&fitted, &scan, &params, FSP_FIT_AUTO, 0, &rep, &d), &d);
    assert_int_equal(rep.path, FSP_FIT_GENERAL);
    for (i = 0; i < rows * cols; i++) {
        fsp_real p[FSP_MASK_DIM], err;
        if (scan.valid[i])
            continue;
        fsp_mask_eval(&fitted, params.uw[i][0], params.uw[i][1], p, NULL, NULL);
        err = fabs(sqrt(p[0] * p[0] + p[2] * p[2]) - radius);
        if (err > worst)
            worst = err;
    }
    sagitta = radius * (1 - cos(theta_hole / 2));
    print_message("hole: surface within %.3g mm of the cylinder (sagitta %.3g mm); rms %.3g mm\n",
                  1e3 * worst, 1e3 * sagitta, 1e3 * rep.errors.rms);
    assert_true(worst < 0.01 * sagitta);
    assert_true(rep.errors.rms < 1e-4);
}

static void a_plane_with_a_hole_is_filled_by_the_plane(void **state)
{
    /* Data affine in (u, w) with a hole over the whole support of cp (6, 8): with the
     * smoothness term the fit is the plane itself, every control point at the plane's
     * value at its Greville abscissae (second differences of a plane vanish, and linear
     * precision of B-splines puts the exact fit there). */
    const fsp_real *ku = fsp_mask_knots_u(), *kw = fsp_mask_knots_w();
    fsp_diag d;
    int i, r, c;
    (void)state;
    fsp_scan_reset(&scan, 120, 140);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    for (i = 0; i < 120 * 140; i++) {
        fsp_real u = params.uw[i][0], w = params.uw[i][1];
        scan.xyz[i][0] = 0.01 * w + 0.002 * u;
        scan.xyz[i][1] = -0.012 * u;
        scan.xyz[i][2] = 0.003 * u - 0.004 * w + 0.1;
        scan.valid[i] = 1;
    }
    hole_over_cp_6_8(&scan, &params);
    assert_result(fit_plain(&fitted, &scan, &params, FSP_FIT_AUTO, 0, NULL, &d), FSP_E_SINGULAR, &d);
    test_poison(&fitted.cp, sizeof fitted.cp);
    assert_ok(fit_smooth(&fitted, &scan, &params, FSP_FIT_AUTO, 0.1, 0, NULL, &d), &d);
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++) {
            fsp_real u = fsp_bspline_greville(ku, 4, r), w = fsp_bspline_greville(kw, 4, c);
            assert_near(fitted.cp[r][c][0], 0.01 * w + 0.002 * u, 1e-11);
            assert_near(fitted.cp[r][c][1], -0.012 * u, 1e-11);
            assert_near(fitted.cp[r][c][2], 0.003 * u - 0.004 * w + 0.1, 1e-11);
            assert_near(fitted.cp[r][c][3], w / FSP_MASK_WMAX, 1e-11);
            assert_near(fitted.cp[r][c][4], u / FSP_MASK_UMAX, 1e-11);
        }
}

static void an_empty_knot_span_is_filled_with_smoothing(void **state)
{
    /* No sample has u in [2, 3) (the span error without the term): with it, the fit is
     * the smooth continuation and stays close to the complete grid's. */
    static fsp_mask complete;
    fsp_diag d;
    int i;
    (void)state;
    assert_ok(fsp_synth_face(&scan, NULL, NULL), NULL);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    assert_ok(fit(&complete, &scan, &params, FSP_FIT_AUTO, 0, NULL, &d), &d);
    for (i = 0; i < scan.rows * scan.cols; i++)
        if (params.uw[i][0] >= 2 && params.uw[i][0] < 3)
            scan.valid[i] = 0;
    assert_result(fit_plain(&fitted, &scan, &params, FSP_FIT_AUTO, 0, NULL, &d), FSP_E_TOO_FEW_POINTS, &d);
    /* (auto fits it without the term: the spans beside it decide every control point) */
    assert_ok(fit_smooth(&fitted, &scan, &params, FSP_FIT_AUTO, FSP_FIT_SMOOTH_DEFAULT, 0, NULL, &d), &d);
    print_message("empty span: cp (4, 8) %.2f mm from the complete fit's\n",
                  1e3 * dist3(fitted.cp[4][8], complete.cp[4][8]));
    assert_true(dist3(fitted.cp[4][8], complete.cp[4][8]) < 0.005);
}

static void bad_smoothing_and_hold_values_are_refused_by_name(void **state)
{
    static const struct {
        fsp_real smooth, hold;
        const char *field;
    } bad[] = {
        { 1e7, 0, "smooth" }, { NAN, 0, "smooth" }, { INFINITY, 0, "smooth" },
        { 0, 25, "hold_radius" }, { 0, NAN, "hold_radius" },
    };
    size_t k, size;
    void *work;
    (void)state;
    assert_ok(fsp_synth_face(&scan, NULL, NULL), NULL);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    work = workspace(&scan, &size);
    for (k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        fsp_fit_desc desc;
        fsp_diag d;
        memset(&desc, 0, sizeof desc);
        desc.smooth = bad[k].smooth;
        desc.hold_radius = bad[k].hold;
        fitted.cp[0][0][0] = 42;
        assert_result(fsp_fit_grid(&fitted, &scan, &params, &desc, work, size, NULL, &d), FSP_E_RANGE, &d);
        assert_string_equal(d.field, bad[k].field);
        assert_near(fitted.cp[0][0][0], 42, 0);
    }
    free(work);
}

/* ---- correction keeps the pinning ---- */

static void pinned_correction_keeps_the_features_and_lowers_the_closest_point_error(void **state)
{
    /* The documented accuracy: pinned with three corrections, the surface at the Greville
     * values of the four characteristic control points stays within 0.03 eye distances
     * of the analytic face's features, and rms_closest is at least 15 % lower than the
     * pinned fit's without correction. */
    fsp_landmarks lm;
    fsp_real feat[FSP_FEATURE_COUNT][3], eye_dist;
    fsp_fit_report rep;
    fsp_diag d;
    int f;
    (void)state;
    eye_dist = synth_face_features(&scan, &lm, feat);
    assert_ok(fsp_param_pinned(&params, &scan, &lm, &d), &d);
    assert_ok(fit(&fitted, &scan, &params, FSP_FIT_AUTO, 3, &rep, &d), &d);
    print_message("pinned: rms_closest %.4g mm, after 3 corrections %.4g mm (%.1f %% lower)\n",
                  1e3 * rep.round[0].rms_closest, 1e3 * rep.round[3].rms_closest,
                  100 * (1 - rep.round[3].rms_closest / rep.round[0].rms_closest));
    assert_true(rep.round[3].rms_closest <= 0.85 * rep.round[0].rms_closest);
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        int r, c;
        fsp_real p[FSP_MASK_DIM];
        fsp_feature_cp((fsp_feature)f, &r, &c);
        fsp_mask_eval(&fitted, (fsp_real)(r - 1), (fsp_real)(c - 1), p, NULL, NULL);
        print_message("  %s: %.2f %% of the eye distance\n", fsp_feature_name((fsp_feature)f),
                      100 * dist3(p, feat[f]) / eye_dist);
        assert_true(dist3(p, feat[f]) < 0.03 * eye_dist);
    }
}

static void correction_leaves_held_samples_alone(void **state)
{
    /* With a hold radius that covers the whole domain no sample is corrected, so the
     * rounds refit the same data at the same parameters: the mask of round 0, bit for bit. */
    fsp_landmarks lm;
    fsp_fit_desc desc;
    fsp_diag d;
    size_t size;
    void *work;
    fsp_synth_desc sd = { 60, 60, 1, 0, 0 };
    (void)state;
    assert_ok(fsp_synth_face(&scan, &lm, &sd), NULL);
    assert_ok(fsp_param_pinned(&params, &scan, &lm, &d), &d);
    work = workspace(&scan, &size);
    memset(&desc, 0, sizeof desc);
    assert_ok(fsp_fit_grid(&other, &scan, &params, &desc, work, size, NULL, &d), &d);
    desc.corrections = 2;
    desc.hold_radius = 13;
    assert_ok(fsp_fit_grid(&fitted, &scan, &params, &desc, work, size, NULL, &d), &d);
    assert_true(memcmp(fitted.cp, other.cp, sizeof fitted.cp) == 0);
    desc.hold_radius = FSP_FIT_HOLD_DEFAULT;
    assert_ok(fsp_fit_grid(&fitted, &scan, &params, &desc, work, size, NULL, &d), &d);
    assert_true(max_cp_difference(&fitted, &other) > 1e-6);
    free(work);
}

/* What round_fn saw: each round's control points, a copy of its parameters, its errors
 * measured by fsp_fit_errors_compute at those parameters. */
typedef struct rounds_seen {
    int calls, last;
    const fsp_scan *scan;
    fsp_params *uw; /* the last round's parameters */
    fsp_fit_errors e[FSP_FIT_MAX_CORRECTIONS + 1];
    fsp_real cp[FSP_MASK_ROWS][FSP_MASK_COLS][FSP_MASK_DIM];
} rounds_seen;

static void see_round(void *user, int round, const fsp_mask *mask, const fsp_real (*uw)[2])
{
    rounds_seen *rs = user;
    fsp_params pa = *rs->uw;
    pa.rows = rs->scan->rows;
    pa.cols = rs->scan->cols;
    assert_int_equal(round, rs->calls);
    rs->calls++;
    rs->last = round;
    memcpy(rs->uw->uw, uw, sizeof(fsp_real[2]) * (size_t)(rs->scan->rows * rs->scan->cols));
    memcpy(rs->cp, mask->cp, sizeof rs->cp);
    pa.uw = rs->uw->uw;
    fsp_fit_errors_compute(&rs->e[round], mask, rs->scan, &pa, 0);
}

static void the_fit_hands_back_the_parameters_its_mask_was_fitted_at(void **state)
{
    /* A pinned fit with three corrections on the synthetic face: the plain least-squares
     * fit at the handed-back parameters, with no correction, is the returned mask (the
     * normal equations at those parameters have one solution); at the pinned ones it is
     * not. Held samples keep their pinned values, the others moved; without correction the
     * handed-back values are the given ones. */
    static fsp_params back, seen_uw;
    fsp_real(*mem)[2];
    fsp_landmarks lm;
    fsp_fit_desc desc;
    fsp_fit_report rep;
    rounds_seen rs;
    fsp_diag d;
    size_t size, n;
    void *work;
    int i, moved = 0, held_moved = 0;
    fsp_synth_desc sd = { 60, 60, 1, 0, 0 };
    (void)state;
    assert_ok(fsp_synth_face(&scan, &lm, &sd), NULL);
    assert_ok(fsp_param_pinned(&params, &scan, &lm, &d), &d);
    n = (size_t)(scan.rows * scan.cols);
    test_params_alloc(&seen_uw, scan.rows, scan.cols);
    back = params;
    mem = malloc(sizeof(fsp_real[2]) * n);
    assert_non_null(mem);
    back.uw = mem;
    back.separable = 0;
    test_poison(mem, sizeof(fsp_real[2]) * n);
    work = workspace(&scan, &size);
    memset(&desc, 0, sizeof desc);
    desc.corrections = 3;
    desc.uw_out = mem;
    memset(&rs, 0, sizeof rs);
    rs.scan = &scan;
    rs.uw = &seen_uw;
    desc.round_fn = see_round;
    desc.round_user = &rs;
    assert_ok(fsp_fit_grid(&fitted, &scan, &params, &desc, work, size, &rep, &d), &d);
    for (i = 0; i < (int)n; i++) {
        fsp_real mv = fabs(mem[i][0] - params.uw[i][0]) + fabs(mem[i][1] - params.uw[i][1]);
        int h = (fabs(params.uw[i][0] - 4) <= FSP_FIT_HOLD_DEFAULT ||
                 fabs(params.uw[i][0] - 7) <= FSP_FIT_HOLD_DEFAULT) &&
                (fabs(params.uw[i][1] - 5) <= FSP_FIT_HOLD_DEFAULT ||
                 fabs(params.uw[i][1] - 8) <= FSP_FIT_HOLD_DEFAULT);
        assert_true(isfinite(mem[i][0]) && isfinite(mem[i][1]));
        moved += !h && mv > 1e-6;
        held_moved += h && mv != 0;
    }
    print_message("handed back: %d of %d samples moved, %d held ones\n", moved, (int)n, held_moved);
    assert_true(moved > (int)n / 2);
    assert_int_equal(held_moved, 0);
    /* round_fn saw every round; the last is the returned mask at the handed-back values,
     * and its figures are the report's */
    assert_int_equal(rs.calls, 4);
    assert_true(memcmp(rs.cp, fitted.cp, sizeof rs.cp) == 0);
    assert_true(memcmp(seen_uw.uw, mem, sizeof(fsp_real[2]) * n) == 0);
    for (i = 0; i <= 3; i++) {
        assert_near(rs.e[i].rms, rep.round[i].rms, 0);
        assert_near(rs.e[i].max_closest, rep.round[i].max_closest, 0);
        assert_near(rs.e[i].rms_closest, rep.round[i].rms_closest, 0);
    }
    desc.corrections = 0;
    desc.uw_out = NULL;
    desc.round_fn = NULL;
    assert_ok(fsp_fit_grid(&other, &scan, &back, &desc, work, size, NULL, &d), &d);
    print_message("refit at the handed-back parameters: within %.3g\n", max_cp_difference(&other, &fitted));
    assert_true(max_cp_difference(&other, &fitted) < 1e-9);
    assert_ok(fsp_fit_grid(&other, &scan, &params, &desc, work, size, NULL, &d), &d);
    assert_true(max_cp_difference(&other, &fitted) > 1e-4);
    /* no correction: the given values; a failed fit leaves the array alone */
    desc.uw_out = mem;
    assert_ok(fsp_fit_grid(&other, &scan, &params, &desc, work, size, NULL, &d), &d);
    assert_true(memcmp(mem, params.uw, sizeof(fsp_real[2]) * n) == 0);
    test_poison(mem, sizeof(fsp_real[2]) * n);
    memcpy(seen_uw.uw, mem, sizeof(fsp_real[2]) * n);
    desc.corrections = FSP_FIT_MAX_CORRECTIONS + 1;
    assert_int_equal(fsp_fit_grid(&other, &scan, &params, &desc, work, size, NULL, &d), FSP_E_RANGE);
    assert_true(memcmp(mem, seen_uw.uw, sizeof(fsp_real[2]) * n) == 0);
    free(work);
    free(mem);
}

/* A noisy cylinder of radius `radius` about the y axis over the whole domain (u down y,
 * w across the angle), equidistant parameters; rows with u in [u0, u1] lose every sample
 * with w below `wcut`, but one sample in `keep` of them: a sparse cut border. */
static void cut_cylinder(fsp_scan *s, fsp_params *p, int n, fsp_real radius, fsp_real noise,
                         fsp_real u0, fsp_real u1, fsp_real wcut, int keep, uint64_t seed)
{
    test_rng rng;
    int g, h;
    rng.s = seed;
    fsp_scan_reset(s, n, n);
    for (g = 0; g < n; g++)
        for (h = 0; h < n; h++) {
            int i = g * n + h;
            fsp_real th = -1.2 + 2.4 * h / (n - 1), y = radius * (1 - 2.0 * g / (n - 1));
            s->xyz[i][0] = radius * sin(th) + test_rng_uniform(&rng, -noise, noise);
            s->xyz[i][1] = y + test_rng_uniform(&rng, -noise, noise);
            s->xyz[i][2] = radius * cos(th) + test_rng_uniform(&rng, -noise, noise);
            s->valid[i] = 1;
        }
    assert_ok(fsp_param_equidistant(p, s), NULL);
    for (g = 0; g < n; g++)
        for (h = 0; h < n; h++) {
            int i = g * n + h;
            if (p->uw[i][0] >= u0 && p->uw[i][0] <= u1 && p->uw[i][1] < wcut && (keep <= 0 || (g * 7 + h) % keep))
                s->valid[i] = 0;
        }
}

/* The largest distance of the surface from the cylinder (| radius of the point - radius |,
 * exact) over a lattice of u in [u0, u1], w in [w0, w1]. */
static fsp_real cylinder_deviation(const fsp_mask *m, fsp_real radius, fsp_real u0, fsp_real u1,
                                   fsp_real w0, fsp_real w1)
{
    fsp_real mx = 0;
    int a, b;
    for (a = 0; a <= 40; a++)
        for (b = 0; b <= 40; b++) {
            fsp_real pt[FSP_MASK_DIM], dv;
            fsp_mask_eval(m, u0 + (u1 - u0) * a / 40, w0 + (w1 - w0) * b / 40, pt, NULL, NULL);
            dv = fabs(sqrt(pt[0] * pt[0] + pt[2] * pt[2]) - radius);
            if (dv > mx)
                mx = dv;
        }
    return mx;
}

static void the_floor_keeps_a_sparse_cut_border_on_the_true_surface(void **state)
{
    /* A cylinder of radius 0.1 with uniform noise of ±0.2 mm, cut at its border: rows
     * u in [3, 8] keep one sample in 47 below w = 1.5 (Fran's scan ends so at her right at
     * eye level). The border column's pivots stay above the auto rule's floor, so without
     * the floor the plain fit follows the few samples there and the surface leaves the
     * cylinder by more than ten times the noise; with it (the default) the thinly covered
     * control points take the smooth continuation, within five times the noise, and the
     * samples stay within that of the surface. The cylinder uncut is floored nowhere and
     * fitted bit for bit as without the floor. */
    const fsp_real radius = 0.1, noise = 2e-4;
    fsp_fit_desc desc;
    fsp_fit_report rep, rep_off;
    fsp_diag d;
    size_t size;
    void *work;
    fsp_real dev_off, dev_on;
    (void)state;
    cut_cylinder(&scan, &params, 100, radius, noise, 3, 8, 1.5, 47, 7);
    work = workspace(&scan, &size);
    memset(&desc, 0, sizeof desc);
    desc.corrections = 3;
    desc.floor_coverage = -1;
    assert_ok(fsp_fit_grid(&other, &scan, &params, &desc, work, size, &rep_off, &d), &d);
    desc.floor_coverage = 0;
    test_poison(&rep, sizeof rep);
    assert_ok(fsp_fit_grid(&fitted, &scan, &params, &desc, work, size, &rep, &d), &d);
    dev_off = cylinder_deviation(&other, radius, 0, 10, 0, 13);
    dev_on = cylinder_deviation(&fitted, radius, 0, 10, 0, 13);
    print_message("sparse cut border: min_pivot %.3g, coverage %.3g; off the cylinder by %.3g mm "
                  "without the floor, %.3g mm with it (%d control points floored); max_closest %.3g mm\n",
                  rep_off.min_pivot, rep.min_coverage, 1e3 * dev_off, 1e3 * dev_on, rep.floored,
                  1e3 * rep.errors.max_closest);
    assert_true(rep_off.min_pivot > FSP_FIT_AUTO_PIVOT);
    assert_int_equal(rep_off.floored, 0);
    assert_true(dev_off > 10 * noise);
    assert_true(rep.floored > 0 && rep.min_coverage < FSP_FIT_FLOOR_COVERAGE);
    assert_true(dev_on < 5 * noise);
    assert_true(rep.errors.max_closest < 5 * noise);
    /* uncut: no floor, the same bits */
    cut_cylinder(&scan, &params, 100, radius, noise, 3, 8, -1, 0, 7);
    desc.floor_coverage = -1;
    assert_ok(fsp_fit_grid(&other, &scan, &params, &desc, work, size, &rep_off, &d), &d);
    desc.floor_coverage = 0;
    assert_ok(fsp_fit_grid(&fitted, &scan, &params, &desc, work, size, &rep, &d), &d);
    print_message("uncut: coverage %.3g, %d floored, off the cylinder by %.3g mm\n", rep.min_coverage,
                  rep.floored, 1e3 * cylinder_deviation(&fitted, radius, 0, 10, 0, 13));
    assert_int_equal(rep.floored, 0);
    assert_true(rep.min_coverage > FSP_FIT_FLOOR_COVERAGE);
    assert_true(memcmp(fitted.cp, other.cp, sizeof fitted.cp) == 0);
    free(work);
}

static void the_floor_weighs_a_control_point_by_its_support_s_coverage(void **state)
{
    /* Coverage is A[i][i] / tr(A) against ∫B_r² ∫B_c² / (Σ∫B_u² Σ∫B_w²): for samples
     * spread evenly over the whole domain it is near 1 for every control point (the sums
     * approach the integrals; 1 within 10 % on a 200 x 200 grid), whatever the scan's
     * units; an empty support gives 0. */
    fsp_fit_report rep;
    fsp_diag d;
    int i;
    (void)state;
    cut_cylinder(&scan, &params, 200, 1e3, 0, 3, 8, -1, 0, 1);
    assert_ok(fit(&fitted, &scan, &params, FSP_FIT_AUTO, 0, &rep, &d), &d);
    print_message("even samples: the smallest coverage %.4f\n", rep.min_coverage);
    assert_near(rep.min_coverage, 1, 0.1);
    assert_int_equal(rep.floored, 0);
    /* the hole of fit's "a hole over a control point's support" tests: coverage 0 there */
    for (i = 0; i < scan.rows * scan.cols; i++)
        if (params.uw[i][0] > 3 && params.uw[i][0] < 7 && params.uw[i][1] > 3 && params.uw[i][1] < 7)
            scan.valid[i] = 0;
    assert_ok(fit(&fitted, &scan, &params, FSP_FIT_AUTO, 0, &rep, &d), &d);
    print_message("hole: coverage %.4f, %d floored, %d undetermined\n", rep.min_coverage, rep.floored,
                  rep.undetermined);
    assert_near(rep.min_coverage, 0, 0);
    assert_true(rep.floored >= rep.undetermined && rep.undetermined > 0);
}

static void the_coarse_stage_undoes_a_warped_parameterisation_faster_than_plain_rounds(void **state)
{
    /* A mask sampled at equidistant parameters on a 200 x 200 grid is a surface the net
     * represents exactly, so the closest-point error of the best fit is zero. Fitted with
     * parameters warped away from the sampling ones (u + 0.5 sin(pi u / 5) and likewise
     * in w, monotone), correction has to slide every sample back. The coarse stage runs
     * there (200 >= 2 x FSP_FIT_COARSE_SAMPLES) and, after the same three rounds, leaves
     * under half of what three plain rounds leave (they keep 0.83 of the uncorrected
     * error; with the stage 0.37, measured) and under half of the uncorrected error. */
    const fsp_real PI = 3.14159265358979323846;
    fsp_fit_report rep, plain;
    fsp_fit_desc desc;
    fsp_diag d;
    size_t size;
    void *work;
    int i, n = 200;
    (void)state;
    if (sanitized())
        skip();
    /* the truth: the synthetic face's equidistant fit, a smooth face-like net */
    assert_ok(fsp_synth_face(&scan, NULL, NULL), NULL);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    fsp_mask_init(&truth);
    assert_ok(fit(&truth, &scan, &params, FSP_FIT_AUTO, 0, NULL, &d), &d);
    fsp_scan_reset(&scan, n, n);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    sample(&scan, &truth, &params, n, n);
    for (i = 0; i < n * n; i++) {
        fsp_real u = params.uw[i][0], w = params.uw[i][1];
        params.uw[i][0] = u + 0.5 * sin(PI * u / 5);
        params.uw[i][1] = w + 0.5 * sin(PI * w / 6.5);
    }
    params.separable = 0;
    work = workspace(&scan, &size);
    memset(&desc, 0, sizeof desc);
    desc.corrections = 3;
    desc.coarse = -1;
    assert_ok(fsp_fit_grid(&fitted, &scan, &params, &desc, work, size, &plain, &d), &d);
    assert_int_equal(plain.coarse_rounds, 0);
    desc.coarse = 0;
    assert_ok(fsp_fit_grid(&fitted, &scan, &params, &desc, work, size, &rep, &d), &d);
    print_message("warped: rms_closest %.4g; 3 plain rounds %.4g; 3 rounds with a coarse stage of "
                  "%d rounds %.4g\n", rep.round[0].rms_closest, plain.round[3].rms_closest,
                  rep.coarse_rounds, rep.round[3].rms_closest);
    assert_true(rep.coarse_rounds >= 1 && rep.coarse_rounds <= FSP_FIT_COARSE_ROUNDS);
    assert_true(rep.round[3].rms_closest < 0.5 * plain.round[3].rms_closest);
    assert_true(rep.round[3].rms_closest < 0.5 * rep.round[0].rms_closest);
    free(work);
}

static void below_twice_the_coarse_size_the_stage_corrects_every_sample_faster_than_plain_rounds(void **state)
{
    /* On a 60 x 60 grid (under 2 x FSP_FIT_COARSE_SAMPLES) the coarse grid is the grid: the
     * stage's k rounds project and refit every sample, with the momentum
     * FSP_FIT_COARSE_MOMENTUM, the one after them projects and finds the gain under
     * FSP_FIT_COARSE_GAIN, and the round's refit follows. That is k + 1 projections and
     * refits of every sample, like k + 1 plain rounds, and the momentum must leave the
     * samples no farther from the surface than those plain rounds do (the 2 mm noise
     * makes the gain small after a few rounds, so that k + 1 stays within
     * FSP_FIT_MAX_CORRECTIONS). Without the momentum the stage is those plain rounds, bit
     * for bit, so the gain is asked strictly: measured (this code, synthetic 60 x 60 face,
     * 2 mm noise) 4 stage rounds 1.9239 mm against 5 plain rounds 1.9484 mm, 1.3 % lower;
     * the bound asks for half of that. */
    fsp_landmarks lm;
    fsp_fit_report rep, plain;
    fsp_fit_desc desc;
    fsp_diag d;
    size_t size;
    void *work;
    fsp_synth_desc sd = { 60, 60, 1, 0.002, 0 };
    (void)state;
    assert_ok(fsp_synth_face(&scan, &lm, &sd), NULL);
    assert_ok(fsp_param_pinned(&params, &scan, &lm, &d), &d);
    work = workspace(&scan, &size);
    memset(&desc, 0, sizeof desc);
    desc.corrections = 1;
    assert_ok(fsp_fit_grid(&fitted, &scan, &params, &desc, work, size, &rep, &d), &d);
    assert_true(rep.coarse_rounds >= 1 && rep.coarse_rounds + 1 <= FSP_FIT_MAX_CORRECTIONS);
    desc.corrections = rep.coarse_rounds + 1;
    desc.coarse = -1;
    assert_ok(fsp_fit_grid(&other, &scan, &params, &desc, work, size, &plain, &d), &d);
    print_message("60 x 60: the stage ran %d rounds: rms_closest %.5g mm; %d plain rounds %.5g mm\n",
                  rep.coarse_rounds, rep.errors.rms_closest * 1000, desc.corrections,
                  plain.errors.rms_closest * 1000);
    assert_true(rep.errors.rms_closest < (1 - 0.0065) * plain.errors.rms_closest);
    free(work);
}


/* ---- smoothing auto (the default): what the data decide ---- */

static void the_default_fit_recovers_an_exact_bicubic_surface_on_both_paths(void **state)
{
    /* A random net sampled on 200 x 200 at the equidistant parameters is a surface the
     * plain least-squares fit reproduces exactly: with no descriptor at all (the
     * defaults) the fit is that plain one, on the separable path, to 1e-8. */
    test_rng rng = { 31 };
    fsp_fit_desc desc;
    fsp_fit_report rep;
    fsp_diag d;
    size_t size;
    void *work;
    (void)state;
    random_truth(&truth, &rng);
    fsp_scan_reset(&scan, 200, 200);
    fsp_param_equidistant(&params, &scan);
    sample(&scan, &truth, &params, 200, 200);
    work = workspace(&scan, &size);
    test_poison(&fitted.cp, sizeof fitted.cp);
    test_poison(&rep, sizeof rep);
    assert_ok(fsp_fit_grid(&fitted, &scan, &params, NULL, work, size, &rep, &d), &d);
    print_message("default: path %s, lambda %g, %d undetermined, smallest pivot %.3g of the mean; "
                  "control points within %.3g\n", rep.path == FSP_FIT_SEPARABLE ? "separable" : "general",
                  rep.smooth, rep.undetermined, rep.min_pivot, max_cp_difference(&fitted, &truth));
    assert_int_equal(rep.path, FSP_FIT_SEPARABLE);
    assert_near(rep.smooth, 0, 0);
    assert_int_equal(rep.undetermined, 0);
    assert_int_equal(rep.auto_refuses, 0);
    assert_true(rep.min_pivot > FSP_FIT_AUTO_PIVOT && rep.min_pivot <= 1);
    assert_true(max_cp_difference(&fitted, &truth) <= 1e-8);
    memset(&desc, 0, sizeof desc);
    desc.path = FSP_FIT_GENERAL;
    test_poison(&fitted.cp, sizeof fitted.cp);
    assert_ok(fsp_fit_grid(&fitted, &scan, &params, &desc, work, size, &rep, &d), &d);
    assert_int_equal(rep.path, FSP_FIT_GENERAL);
    assert_near(rep.smooth, 0, 0);
    assert_true(max_cp_difference(&fitted, &truth) <= 1e-8);
    free(work);
}

/* How many valid samples lie in the support of control point (r, c): u strictly between
 * knots r and r + 4 of the u knots (w likewise), the ends of the domain included. */
static int support_samples(const fsp_scan *s, const fsp_params *p, int r, int c)
{
    const fsp_real *ku = fsp_mask_knots_u(), *kw = fsp_mask_knots_w();
    int i, n = 0;
    for (i = 0; i < s->rows * s->cols; i++) {
        fsp_real u = p->uw[i][0], w = p->uw[i][1];
        int in_u = (u > ku[r] && u < ku[r + 4]) || (r == 0 && u == 0) ||
                   (r == FSP_MASK_ROWS - 1 && u == FSP_MASK_UMAX);
        int in_w = (w > kw[c] && w < kw[c + 4]) || (c == 0 && w == 0) ||
                   (c == FSP_MASK_COLS - 1 && w == FSP_MASK_WMAX);
        n += s->valid[i] && in_u && in_w;
    }
    return n;
}

static int empty_supports(const fsp_scan *s, const fsp_params *p)
{
    int r, c, n = 0;
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++)
            n += support_samples(s, p, r, c) == 0;
    return n;
}

static void auto_smooths_exactly_where_a_hole_empties_control_point_supports(void **state)
{
    /* Square holes u, w in (3, 3 + k) in the synthetic face. A control point whose
     * support the hole empties has no data at all; the others keep a part of their
     * support, which here still decides them: auto's count of undetermined control
     * points is the count of emptied supports (0, 0, 1, 4, 9 for k = 2..6), and λ is the
     * default exactly when it is not 0. The complete grid decides everything. */
    fsp_fit_report rep;
    fsp_diag d;
    int k, i;
    (void)state;
    if (sanitized())
        skip();
    assert_ok(fsp_synth_face(&scan, NULL, NULL), NULL);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    test_poison(&rep, sizeof rep);
    assert_ok(fit(&fitted, &scan, &params, FSP_FIT_AUTO, 0, &rep, &d), &d);
    assert_int_equal(empty_supports(&scan, &params), 0);
    assert_int_equal(rep.undetermined, 0);
    assert_near(rep.smooth, 0, 0);
    assert_int_equal(rep.path, FSP_FIT_SEPARABLE);
    for (k = 2; k <= 6; k++) {
        int want;
        assert_ok(fsp_synth_face(&scan, NULL, NULL), NULL);
        for (i = 0; i < scan.rows * scan.cols; i++)
            if (params.uw[i][0] > 3 && params.uw[i][0] < 3 + k && params.uw[i][1] > 3 && params.uw[i][1] < 3 + k)
                scan.valid[i] = 0;
        want = empty_supports(&scan, &params);
        test_poison(&rep, sizeof rep);
        assert_ok(fit(&fitted, &scan, &params, FSP_FIT_AUTO, 0, &rep, &d), &d);
        print_message("hole (3, %d)^2: %d emptied supports, %d undetermined, lambda %g\n", 3 + k, want,
                      rep.undetermined, rep.smooth);
        assert_int_equal(want, k <= 3 ? 0 : (k - 3) * (k - 3));
        assert_int_equal(rep.undetermined, want);
        assert_near(rep.smooth, want ? FSP_FIT_SMOOTH_DEFAULT : 0, 0);
        assert_int_equal(rep.path, FSP_FIT_GENERAL);
        assert_int_equal(rep.auto_refuses, 0);
    }
}

static void auto_counts_a_support_with_data_only_at_its_edge_as_undetermined(void **state)
{
    /* A hole u in (3, 8), w in (3.1, 8): the supports of control points (6, 7) and (7, 7)
     * are empty, those of (6, 6) and (7, 6) keep only samples with w in (3, 3.1), where
     * their basis function is below 0.1³/6. Their diagonals of CᵀC, summed here from the
     * basis independently, are far below FSP_FIT_AUTO_PIVOT times the mean diagonal, so
     * their pivots are too: four control points the data do not decide, two more than
     * the empty supports. */
    const fsp_real *ku = fsp_mask_knots_u(), *kw = fsp_mask_knots_w();
    static fsp_real diag_a[FSP_MASK_ROWS][FSP_MASK_COLS];
    fsp_fit_report rep;
    fsp_diag d;
    fsp_real trace = 0;
    int i, r, c, small = 0;
    (void)state;
    assert_ok(fsp_synth_face(&scan, NULL, NULL), NULL);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    for (i = 0; i < scan.rows * scan.cols; i++)
        if (params.uw[i][0] > 3 && params.uw[i][0] < 8 && params.uw[i][1] > 3.1 && params.uw[i][1] < 8)
            scan.valid[i] = 0;
    memset(diag_a, 0, sizeof diag_a);
    for (i = 0; i < scan.rows * scan.cols; i++) {
        fsp_real bu[4], bw[4], u = params.uw[i][0], w = params.uw[i][1];
        int su, sw, a, b;
        if (!scan.valid[i])
            continue;
        su = fsp_bspline_span(ku, FSP_MASK_ROWS, 4, u);
        sw = fsp_bspline_span(kw, FSP_MASK_COLS, 4, w);
        fsp_bspline_basis(ku, 4, su, u, 0, bu);
        fsp_bspline_basis(kw, 4, sw, w, 0, bw);
        for (a = 0; a < 4; a++)
            for (b = 0; b < 4; b++)
                diag_a[su - 3 + a][sw - 3 + b] += bu[a] * bu[a] * bw[b] * bw[b];
    }
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++)
            trace += diag_a[r][c];
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++)
            small += diag_a[r][c] <= FSP_FIT_AUTO_PIVOT * trace / FSP_MASK_CPS;
    assert_int_equal(empty_supports(&scan, &params), 2);
    assert_int_equal(small, 4);
    assert_true(diag_a[6][6] > 0 && diag_a[7][6] > 0);
    test_poison(&rep, sizeof rep);
    assert_ok(fit(&fitted, &scan, &params, FSP_FIT_AUTO, 0, &rep, &d), &d);
    assert_int_equal(rep.undetermined, small);
    assert_near(rep.smooth, FSP_FIT_SMOOTH_DEFAULT, 0);
}

/* A grid of rows x cols samples of the synthetic face's shape (any size, even 2 x 2). */
static void small_grid(fsp_scan *s, int rows, int cols)
{
    int g, h;
    fsp_scan_reset(s, rows, cols);
    for (g = 0; g < rows; g++)
        for (h = 0; h < cols; h++) {
            fsp_real th = 2.0 * ((fsp_real)h / (cols - 1) - 0.5), y = 0.1 - 0.2 * g / (rows - 1);
            s->xyz[g * cols + h][0] = 0.1 * sin(th);
            s->xyz[g * cols + h][1] = y;
            s->xyz[g * cols + h][2] = 0.1 * cos(th);
            s->valid[g * cols + h] = 1;
        }
}

static void auto_refuses_what_the_data_decide_too_little_and_an_explicit_lambda_insists(void **state)
{
    /* 2 x 2, 13 x 13 and a pinned 12 x 12 grid hold fewer samples than the 208 control
     * points; a hole over u in (3, 10], w in (3, 13] empties the supports of rows 6..12,
     * columns 6..15 of the net, 70 control points, more than auto leaves to the term.
     * Each is refused, naming the count, the mask left as it was; with an explicit λ
     * each fits, and the report says auto would have refused. */
    static const int sizes[][2] = { { 2, 2 }, { 13, 13 }, { 12, 12 } };
    fsp_landmarks lm = { { 3, 3, 8, 8 }, { 3, 8, 3, 8 } };
    fsp_fit_report rep;
    fsp_diag d;
    char want[64];
    size_t k;
    int i;
    (void)state;
    for (k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
        small_grid(&scan, sizes[k][0], sizes[k][1]);
        if (k == 2)
            assert_ok(fsp_param_pinned(&params, &scan, &lm, &d), &d);
        else
            assert_ok(fsp_param_equidistant(&params, &scan), NULL);
        fsp_mask_init(&fitted);
        fitted.cp[0][0][0] = 42;
        assert_result(fit(&fitted, &scan, &params, FSP_FIT_AUTO, 0, NULL, &d), FSP_E_TOO_FEW_POINTS, &d);
        assert_string_equal(d.field, "points");
        snprintf(want, sizeof want, "%d valid samples cannot decide the 208", sizes[k][0] * sizes[k][1]);
        assert_non_null(strstr(d.message, want));
        assert_near(fitted.cp[0][0][0], 42, 0);
        test_poison(&rep, sizeof rep);
        assert_ok(fit_smooth(&fitted, &scan, &params, FSP_FIT_AUTO, FSP_FIT_SMOOTH_DEFAULT, 0, &rep, &d), &d);
        assert_int_equal(rep.auto_refuses, 1);
        assert_int_equal(rep.points, sizes[k][0] * sizes[k][1]);
        assert_near(rep.smooth, FSP_FIT_SMOOTH_DEFAULT, 0);
    }
    assert_ok(fsp_synth_face(&scan, NULL, NULL), NULL);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    for (i = 0; i < scan.rows * scan.cols; i++)
        if (params.uw[i][0] > 3 && params.uw[i][1] > 3)
            scan.valid[i] = 0;
    assert_int_equal(empty_supports(&scan, &params), 70);
    test_poison(&rep, sizeof rep);
    assert_ok(fit_smooth(&other, &scan, &params, FSP_FIT_AUTO, FSP_FIT_SMOOTH_DEFAULT, 0, &rep, &d), &d);
    assert_int_equal(rep.auto_refuses, 1);
    /* the emptied supports at least (their pivots are 0), and the few beside the hole
     * whose data lie only at the edge of their support */
    print_message("hole u > 3, w > 3: 70 emptied supports, %d undetermined\n", rep.undetermined);
    assert_in_range(rep.undetermined, 70, 80);
    fitted.cp[0][0][0] = 42;
    assert_result(fit(&fitted, &scan, &params, FSP_FIT_AUTO, 0, NULL, &d), FSP_E_TOO_FEW_POINTS, &d);
    assert_string_equal(d.field, "cp");
    assert_in_range(d.index, 0, FSP_MASK_CPS - 1);
    snprintf(want, sizeof want, "%d of the 208 control points", rep.undetermined);
    assert_non_null(strstr(d.message, want));
    assert_near(fitted.cp[0][0][0], 42, 0);
}

static void auto_on_a_complete_grid_of_15_columns_smooths_one_control_point_a_row(void **state)
{
    /* 15 columns cannot decide the 16 control points of a row of the net (BwᵀBw has rank
     * 15 at most), 17 rows decide the 13 of a column: on the separable path the
     * Kronecker pivots find one undetermined control point in each of the 13 rows, and
     * the term fills them. */
    fsp_fit_report rep;
    fsp_diag d;
    (void)state;
    small_grid(&scan, 17, 15);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    test_poison(&rep, sizeof rep);
    test_poison(&fitted.cp, sizeof fitted.cp);
    assert_ok(fit(&fitted, &scan, &params, FSP_FIT_AUTO, 0, &rep, &d), &d);
    assert_int_equal(rep.path, FSP_FIT_SEPARABLE);
    assert_int_equal(rep.undetermined, FSP_MASK_ROWS);
    assert_near(rep.smooth, FSP_FIT_SMOOTH_DEFAULT, 0);
    assert_true(rep.errors.rms < 1e-6);
    /* one more column decides them all */
    small_grid(&scan, 17, 16);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    assert_ok(fit(&fitted, &scan, &params, FSP_FIT_AUTO, 0, &rep, &d), &d);
    assert_int_equal(rep.undetermined, 0);
    assert_near(rep.smooth, 0, 0);
}

/* ---- the smoothness term against the normal equations solved densely ---- */

/* The thin-plate penalty S of fit.h, written out from its definition there: second divided
 * differences of the net over the Greville abscissae (listed here, not computed), along
 * columns, along rows, and the twist √2 (…) / (hu hw) of every cell. Adds the stencils'
 * outer products into the dense 208 x 208 `s` and returns tr(S). */
static fsp_real dense_penalty(fsp_real *s)
{
    enum { NR = FSP_MASK_ROWS, NC = FSP_MASK_COLS, N = FSP_MASK_CPS };
    fsp_real gu[NR], gw[NC], tr = 0;
    int r, c, p;
    for (r = 0; r < NR; r++)
        gu[r] = r == 0 ? 0 : r == 1 ? 1.0 / 3 : r == NR - 2 ? 29.0 / 3 : r == NR - 1 ? 10 : r - 1;
    for (c = 0; c < NC; c++)
        gw[c] = c == 0 ? 0 : c == 1 ? 1.0 / 3 : c == NC - 2 ? 38.0 / 3 : c == NC - 1 ? 13 : c - 1;
    memset(s, 0, sizeof(fsp_real) * N * N);
    for (p = 0; p < 3; p++) { /* 0: along columns (u), 1: along rows (w), 2: twists */
        int rn = p == 0 ? NR - 1 : NR, cn = p == 1 ? NC - 1 : NC;
        for (r = p == 0 ? 1 : 0; r < (p == 2 ? NR - 1 : rn); r++)
            for (c = p == 1 ? 1 : 0; c < (p == 2 ? NC - 1 : cn); c++) {
                int idx[4], n, a, b;
                fsp_real v[4];
                if (p < 2) {
                    const fsp_real *g = p == 0 ? gu : gw;
                    int k = p == 0 ? r : c, stride = p == 0 ? NC : 1;
                    fsp_real h0 = g[k] - g[k - 1], h1 = g[k + 1] - g[k], f = 2 / (h0 + h1);
                    n = 3;
                    idx[0] = r * NC + c - stride, idx[1] = r * NC + c, idx[2] = r * NC + c + stride;
                    v[0] = f / h0, v[1] = -f / h0 - f / h1, v[2] = f / h1;
                } else {
                    fsp_real f = sqrt(2.0) / ((gu[r + 1] - gu[r]) * (gw[c + 1] - gw[c]));
                    n = 4;
                    idx[0] = r * NC + c, idx[1] = r * NC + c + 1, idx[2] = (r + 1) * NC + c,
                    idx[3] = (r + 1) * NC + c + 1;
                    v[0] = f, v[1] = -f, v[2] = -f, v[3] = f;
                }
                for (a = 0; a < n; a++) {
                    tr += v[a] * v[a];
                    for (b = 0; b < n; b++)
                        s[idx[a] * N + idx[b]] += v[a] * v[b];
                }
            }
    }
    return tr;
}

/* The fit of fit.h solved densely: (CᵀWC + λ σ S) B = CᵀWD with σ = tr(CᵀWC) / tr(S), C
 * from the B-spline basis at each valid sample's parameters, by dense Cholesky. */
static void dense_smooth_fit(fsp_mask *m, const fsp_scan *s, const fsp_params *p, fsp_real lambda)
{
    enum { N = FSP_MASK_CPS, D = FSP_MASK_DIM };
    const fsp_real *ku = fsp_mask_knots_u(), *kw = fsp_mask_knots_w();
    fsp_real *a = calloc((size_t)N * N, sizeof *a), *pen = calloc((size_t)N * N, sizeof *pen);
    fsp_real b[N * D] = { 0 }, tra = 0, trs;
    int i, j, k, pivot;
    assert_non_null(a);
    assert_non_null(pen);
    for (i = 0; i < s->rows * s->cols; i++) {
        fsp_real bu[4], bw[4], d[D];
        int su, sw, x, y, idx[16];
        fsp_real val[16];
        if (!s->valid[i])
            continue;
        su = fsp_bspline_span(ku, FSP_MASK_ROWS, 4, p->uw[i][0]);
        sw = fsp_bspline_span(kw, FSP_MASK_COLS, 4, p->uw[i][1]);
        fsp_bspline_basis(ku, 4, su, p->uw[i][0], 0, bu);
        fsp_bspline_basis(kw, 4, sw, p->uw[i][1], 0, bw);
        d[0] = s->xyz[i][0], d[1] = s->xyz[i][1], d[2] = s->xyz[i][2];
        d[3] = (fsp_real)(i % s->cols) / (s->cols - 1), d[4] = (fsp_real)(i / s->cols) / (s->rows - 1);
        for (x = 0; x < 4; x++)
            for (y = 0; y < 4; y++) {
                idx[x * 4 + y] = (su - 3 + x) * FSP_MASK_COLS + sw - 3 + y;
                val[x * 4 + y] = bu[x] * bw[y];
            }
        for (x = 0; x < 16; x++) {
            for (y = 0; y < 16; y++)
                a[idx[x] * N + idx[y]] += val[x] * val[y];
            for (k = 0; k < D; k++)
                b[idx[x] * D + k] += val[x] * d[k];
        }
    }
    for (i = 0; i < N; i++)
        tra += a[i * N + i];
    trs = dense_penalty(pen);
    for (i = 0; i < N; i++)
        for (j = 0; j < N; j++)
            a[i * N + j] += lambda * tra / trs * pen[i * N + j];
    assert_ok(fsp_solve_cholesky(a, N, b, D, 1e-14, &pivot, NULL), NULL);
    fsp_mask_init(m);
    for (i = 0; i < N; i++)
        for (k = 0; k < D; k++)
            m->cp[i / FSP_MASK_COLS][i % FSP_MASK_COLS][k] = b[i * D + k];
    free(a);
    free(pen);
}

static void smoothing_solves_the_penalised_normal_equations_of_fit_h_on_both_paths(void **state)
{
    /* A random net sampled with 5 % noise on a 40 x 48 grid: with λ = 0.05 the fit must be
     * the dense solution of (CᵀC + λ σ S) B = CᵀD built here from fit.h's definition; a
     * weight of S off by any factor moves the control points far more than 1e-9. The grid
     * once complete (separable path), once with a hole (general path). */
    const fsp_real lambda = 0.05;
    fsp_fit_report rep;
    fsp_diag d;
    test_rng rng = { 22 };
    fsp_real plain_move;
    int i, rows = 40, cols = 48;
    (void)state;
    random_truth(&truth, &rng);
    fsp_scan_reset(&scan, rows, cols);
    assert_ok(fsp_param_equidistant(&params, &scan), NULL);
    sample(&scan, &truth, &params, rows, cols);
    for (i = 0; i < rows * cols; i++)
        scan.xyz[i][i % 3] += 0.05 * test_rng_normal(&rng);
    dense_smooth_fit(&other, &scan, &params, lambda);
    assert_ok(fit_smooth(&fitted, &scan, &params, FSP_FIT_AUTO, lambda, 0, &rep, &d), &d);
    assert_int_equal(rep.path, FSP_FIT_SEPARABLE);
    print_message("complete: the fit within %.3g of the dense solution\n", max_cp_difference(&fitted, &other));
    assert_true(max_cp_difference(&fitted, &other) < 1e-9);
    /* the term matters here: the plain fit is far from the smoothed one */
    assert_ok(fit_plain(&fitted, &scan, &params, FSP_FIT_AUTO, 0, NULL, &d), &d);
    plain_move = max_cp_difference(&fitted, &other);
    print_message("complete: the plain fit %.3g from it\n", plain_move);
    assert_true(plain_move > 1e-2);
    for (i = 0; i < rows * cols; i++)
        if (params.uw[i][0] > 3 && params.uw[i][0] < 6 && params.uw[i][1] > 4 && params.uw[i][1] < 8)
            scan.valid[i] = 0;
    dense_smooth_fit(&other, &scan, &params, lambda);
    assert_ok(fit_smooth(&fitted, &scan, &params, FSP_FIT_AUTO, lambda, 0, &rep, &d), &d);
    assert_int_equal(rep.path, FSP_FIT_GENERAL);
    print_message("with a hole: the fit within %.3g of the dense solution\n", max_cp_difference(&fitted, &other));
    assert_true(max_cp_difference(&fitted, &other) < 1e-9);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(fit_recovers_a_random_spline_from_200x200_samples_on_both_paths),
        cmocka_unit_test(separable_and_general_paths_agree_on_the_synthetic_face),
        cmocka_unit_test(general_path_recovers_an_exact_spline_with_ten_percent_missing),
        cmocka_unit_test(fitted_surface_of_a_plane_is_that_plane),
        cmocka_unit_test(pinned_parameters_put_the_features_at_their_control_points),
        cmocka_unit_test(parameter_correction_lowers_the_closest_point_error),
        cmocka_unit_test(projection_finds_a_point_offset_along_the_normal),
        cmocka_unit_test(an_empty_knot_span_is_an_error_naming_the_span),
        cmocka_unit_test(an_undetermined_control_point_is_singular_and_named),
        cmocka_unit_test(weights_of_zero_act_as_missing_samples),
        cmocka_unit_test(a_small_or_misaligned_workspace_is_refused),
        cmocka_unit_test(errors_of_a_mask_against_its_own_samples_are_zero),
        cmocka_unit_test(errors_of_a_refined_mask_measure_an_overlay_bump_on_a_plane),
        cmocka_unit_test(errors_of_a_refined_mask_against_its_own_samples_are_zero_and_its_bases_are_not),
        cmocka_unit_test(pinned_fit_of_fran_puts_the_control_points_on_her_features),
        cmocka_unit_test(auto_smoothing_s_lambda_changes_the_complete_synthetic_face_far_less_than_its_rms),
        cmocka_unit_test(separable_and_general_paths_agree_with_smoothing),
        cmocka_unit_test(a_hole_over_a_control_points_support_fits_with_smoothing_and_fails_without),
        cmocka_unit_test(a_plane_with_a_hole_is_filled_by_the_plane),
        cmocka_unit_test(an_empty_knot_span_is_filled_with_smoothing),
        cmocka_unit_test(bad_smoothing_and_hold_values_are_refused_by_name),
        cmocka_unit_test(pinned_correction_keeps_the_features_and_lowers_the_closest_point_error),
        cmocka_unit_test(correction_leaves_held_samples_alone),
        cmocka_unit_test(the_fit_hands_back_the_parameters_its_mask_was_fitted_at),
        cmocka_unit_test(the_floor_keeps_a_sparse_cut_border_on_the_true_surface),
        cmocka_unit_test(the_floor_weighs_a_control_point_by_its_support_s_coverage),
        cmocka_unit_test(the_coarse_stage_undoes_a_warped_parameterisation_faster_than_plain_rounds),
        cmocka_unit_test(below_twice_the_coarse_size_the_stage_corrects_every_sample_faster_than_plain_rounds),
        cmocka_unit_test(the_default_fit_recovers_an_exact_bicubic_surface_on_both_paths),
        cmocka_unit_test(auto_smooths_exactly_where_a_hole_empties_control_point_supports),
        cmocka_unit_test(auto_counts_a_support_with_data_only_at_its_edge_as_undetermined),
        cmocka_unit_test(auto_refuses_what_the_data_decide_too_little_and_an_explicit_lambda_insists),
        cmocka_unit_test(auto_on_a_complete_grid_of_15_columns_smooths_one_control_point_a_row),
        cmocka_unit_test(smoothing_solves_the_penalised_normal_equations_of_fit_h_on_both_paths),
    };
    test_scan_alloc(&scan, FSP_SCAN_MAX_ROWS, FSP_SCAN_MAX_COLS);
    test_params_alloc(&params, FSP_SCAN_MAX_ROWS, FSP_SCAN_MAX_COLS);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
