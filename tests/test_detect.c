/* tests/test_detect.c — the characteristic points by dlib on rendered views
 * (tools/features/detect.c, dlib_detect.cc): against truth from independent sources (the
 * ICT-FaceKit model's own 68 landmark vertices, tests/data/ict_landmark_vertices.json, on
 * the shipped head; Fran's hand-picked points), in other units and poses (the mesh scaled
 * and rotated here), with eye openings as holes, on non-faces, and the wrapper's errors.
 * Errors are the distance between the found and the true point on the scanned surface
 * over the true eye distance (tools/features/lmtruth.c, as landmarkbench reports them).
 * Every dlib test skips, saying so, where this build has no dlib or the model
 * (libdlib-data) is not installed. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "detect.h"
#include "facespline/render.h"
#include "dlib_detect.h"
#include "files.h"
#include "import.h"
#include "lmtruth.h"
#include "testutil.h"

#define ICT_HEAD "data/ict/generic_neutral_mesh.obj.gz"
#define ICT_VERTICES "tests/data/ict_landmark_vertices.json"

static char g_dir[] = "/tmp/test_detect.XXXXXX";

static int have_dlib(void)
{
    FILE *f;
    if (!tool_detector_have_dlib()) {
        print_message("skip: this build has no dlib (config.mk found no libdlib-dev)\n");
        return 0;
    }
    if (!(f = fopen(tool_dlib_model_path(), "rb"))) {
        print_message("skip: %s is not installed (libdlib-data)\n", tool_dlib_model_path());
        return 0;
    }
    fclose(f);
    return 1;
}

static int have_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        print_message("skip: %s is absent (run from the source tree)\n", path);
        return 0;
    }
    fclose(f);
    return 1;
}

static int sanitized(void)
{
    return getenv("FSP_SANITIZED") != NULL;
}

/* The ICT head's cases measure accuracy and behaviour on 200 x 200 grids, each an import
 * and detections of 10 to 30 s under ASan + UBSan: they run in the plain pass only. The
 * sanitizer pass keeps the detection path itself on Fran's 49 x 45 grid, the refusal of a
 * non-face and the wrapper's errors (docs/testing.md, "What runs where"). */
static int plain_pass_only(void)
{
    if (!sanitized())
        return 0;
    print_message("skip: an accuracy case of the plain pass (FSP_SANITIZED is set)\n");
    return 1;
}

static tool_import_opts auto_window(void)
{
    tool_import_opts o;
    memset(&o, 0, sizeof o);
    o.region = TOOL_REGION_AUTO;
    o.rows = o.cols = 200;
    return o;
}

static tool_detect_opts dlib_opts(void)
{
    tool_detect_opts o;
    memset(&o, 0, sizeof o);
    o.detector = TOOL_DETECTOR_DLIB;
    return o;
}

/* Each point's error (4 points, then the nose tip when has_nose) / the true eye distance. */
static double errors(double e[5], const fsp_scan *s, const tool_detection *d, const lmtruth *t, int has_nose)
{
    double eye = lmtruth_eye_distance(s, &t->lm), worst = 0;
    int f;
    assert_true(eye > 0);
    for (f = 0; f < 5; f++) {
        double r = f < 4 ? d->found.lm.row[f] : d->found.nose_row, c = f < 4 ? d->found.lm.col[f] : d->found.nose_col;
        double tr = f < 4 ? t->lm.row[f] : t->nose_row, tc = f < 4 ? t->lm.col[f] : t->nose_col;
        e[f] = f < 4 || has_nose ? lmtruth_point_distance(s, r, c, tr, tc) / eye : 0;
        if (e[f] > worst)
            worst = e[f];
    }
    print_message("errors / eye distance: %.3f %.3f %.3f %.3f nose %.3f (score %.2f, %d views)\n", e[0], e[1], e[2],
                  e[3], e[4], d->score, d->views);
    return worst;
}

/* The shipped head, through the head scanner as `fit MESH` takes it, and its truth. */
static fsp_scan *ict_head(lmtruth *t, const char *mesh)
{
    tool_import_opts o = auto_window();
    fsp_scan *s;
    tool_detect_options = dlib_opts();
    s = lmtruth_ict(t, mesh, ICT_VERTICES, &o);
    assert_non_null(s);
    return s;
}

static void dlib_finds_the_shipped_ict_heads_points_within_the_targets(void **state)
{
    lmtruth t;
    tool_detection d;
    tool_detect_opts o = dlib_opts();
    fsp_scan *s;
    double e[5], mean68 = 0, eye;
    int k, q;
    (void)state;
    if (!have_dlib() || !have_file(ICT_HEAD) || plain_pass_only())
        skip();
    s = ict_head(&t, ICT_HEAD);
    test_poison(&d, sizeof d);
    assert_int_equal(tool_detect(&d, s, &o, ICT_HEAD), 0);
    assert_int_equal(d.used, TOOL_DETECTOR_DLIB);
    assert_true(errors(e, s, &d, &t, 1) <= 0.08);
    assert_true(0.25 * (e[0] + e[1] + e[2] + e[3]) <= 0.04);
    assert_true(d.score >= TOOL_DLIB_MIN_SCORE);
    /* the 68 points: on the grid, on its surface, in the markup's order (the model's
     * vertices say where each should be: all but the jaw's silhouette within 0.15) */
    assert_int_equal(d.has68, 1);
    eye = lmtruth_eye_distance(s, &t.lm);
    for (k = 0; k < 68; k++) {
        double p[3], err;
        assert_true(d.p68[k][0] >= 0 && d.p68[k][0] <= s->rows - 1);
        assert_true(d.p68[k][1] >= 0 && d.p68[k][1] <= s->cols - 1);
        assert_int_equal(fsp_scan_point(s, d.p68[k][0], d.p68[k][1], p), 1);
        for (q = 0; q < 3 && !d.filled68[k]; q++)
            assert_near(d.p68[k][2 + q], p[q], 0.02 * eye);
        assert_true(d.conf68[k] >= 0 && d.conf68[k] <= 1);
        err = lmtruth_point_distance(s, d.p68[k][0], d.p68[k][1], t.p68[k][0], t.p68[k][1]) / eye;
        mean68 += err / 68;
        if (err > 0.10)
            print_message("point %d: %.3f\n", k, err);
        /* nose, eyes and outer lips; the jaw's silhouette and the brows are marked where
         * they look in a picture, the model's vertices where the skin is, and the inner
         * lip vertices of a closed mouth lie inside it, out of the scanner's sight */
        if (k >= 27 && k < 60)
            assert_true(err <= 0.20);
    }
    print_message("68 points: mean %.3f\n", mean68);
    for (k = 0; k < 5; k++)
        assert_true(d.found.confidence[k] >= 0.5 && d.found.confidence[k] <= 1);
    free(s);
}

/* Random ICT-FaceKit identities (../shared/data/ict-random: every identity mode drawn at
 * once, the generic head's topology) and a shared identity, through the head scanner as
 * `fit MESH` takes them, against the model's own 68 landmark vertices carried by that
 * topology (tests/data/ict_landmark_vertices.json): each within the targets for the
 * random identities, every point <= 0.08 eye distances and the mean of the four <= 0.04.
 * train12 and train15 are the two held-out heads (train10-19 took no part in choosing the
 * final view's searches) with the largest means in landmarkbench's table (0.039, 0.038);
 * identity003 varies one mode. Skipped, saying so, without the shared data. */
static void dlib_finds_random_identities_points_within_the_targets(void **state)
{
    static const char *const heads[] = { "ict-random/train12.obj.gz", "ict-random/train15.obj.gz",
                                         "ict/identity003.obj" };
    const char *dir = test_shared_data();
    tool_detect_opts o = dlib_opts();
    int k, ran = 0;
    (void)state;
    if (!have_dlib() || plain_pass_only())
        skip();
    if (!dir) {
        print_message("skip: no shared data (../shared/data or FSP_SHARED_DATA) for ict-random\n");
        skip();
    }
    for (k = 0; k < 3; k++) {
        char mesh[1024];
        lmtruth t;
        tool_detection d;
        fsp_scan *s;
        double e[5];
        snprintf(mesh, sizeof mesh, "%s/%s", dir, heads[k]);
        if (access(mesh, R_OK) != 0) {
            print_message("skip: %s is absent\n", mesh);
            continue;
        }
        s = ict_head(&t, mesh);
        test_poison(&d, sizeof d);
        assert_int_equal(tool_detect(&d, s, &o, mesh), 0);
        assert_int_equal(d.used, TOOL_DETECTOR_DLIB);
        print_message("%s: ", heads[k]);
        assert_true(errors(e, s, &d, &t, 1) <= 0.08);
        assert_true(0.25 * (e[0] + e[1] + e[2] + e[3]) <= 0.04);
        free(s);
        ran++;
    }
    if (!ran) {
        print_message("skip: none of the heads is in %s\n", dir);
        skip();
    }
}

/* The same head in millimetres' and kilometres' worth of units: the grids have the same
 * layout, so the points must not move (by more than 0.01 eye distances). */
static void dlib_finds_the_same_points_in_any_units(void **state)
{
    static const double scales[] = { 1e-6, 1e-3, 1e3, 1e6 };
    fsp_mesh m;
    lmtruth t0;
    tool_detection d0;
    tool_detect_opts o = dlib_opts();
    fsp_scan *s0;
    char path[128];
    int k, f;
    (void)state;
    if (!have_dlib() || !have_file(ICT_HEAD) || plain_pass_only())
        skip();
    s0 = ict_head(&t0, ICT_HEAD);
    assert_int_equal(tool_detect(&d0, s0, &o, ICT_HEAD), 0);
    assert_int_equal(tool_load_mesh(&m, ICT_HEAD), 0);
    snprintf(path, sizeof path, "%s/scaled.obj", g_dir);
    for (k = 0; k < 4; k++) {
        lmtruth t;
        tool_detection d;
        fsp_scan *s;
        double eye, worst = 0;
        assert_int_equal(lmtruth_write_transformed(path, &m, scales[k], 0, 0), 0);
        s = ict_head(&t, path);
        assert_int_equal(tool_detect(&d, s, &o, path), 0);
        eye = lmtruth_eye_distance(s, &t.lm);
        for (f = 0; f < 5; f++) {
            double r = f < 4 ? d.found.lm.row[f] : d.found.nose_row, c = f < 4 ? d.found.lm.col[f] : d.found.nose_col;
            double r0 = f < 4 ? d0.found.lm.row[f] : d0.found.nose_row;
            double c0 = f < 4 ? d0.found.lm.col[f] : d0.found.nose_col;
            double mv = lmtruth_point_distance(s, r, c, r0, c0) / eye;
            worst = mv > worst ? mv : worst;
        }
        print_message("x%g: the points moved by at most %.4f eye distances\n", scales[k], worst);
        assert_true(worst <= 0.01);
        free(s);
    }
    unlink(path);
    tool_free_mesh(&m);
    free(s0);
}

/* Turned 25 degrees and pitched 10: the scanner's frame takes the turn, the views the
 * rest; every point within 0.08 eye distances. */
static void dlib_finds_a_turned_and_pitched_head(void **state)
{
    static const double poses[][2] = { { 25, 10 }, { -25, -10 } };
    fsp_mesh m;
    tool_detect_opts o = dlib_opts();
    char path[128];
    int k;
    (void)state;
    if (!have_dlib() || !have_file(ICT_HEAD) || plain_pass_only())
        skip();
    assert_int_equal(tool_load_mesh(&m, ICT_HEAD), 0);
    snprintf(path, sizeof path, "%s/turned.obj", g_dir);
    for (k = 0; k < 2; k++) {
        lmtruth t;
        tool_detection d;
        fsp_scan *s;
        double e[5];
        assert_int_equal(lmtruth_write_transformed(path, &m, 1, poses[k][0], poses[k][1]), 0);
        s = ict_head(&t, path);
        assert_int_equal(tool_detect(&d, s, &o, path), 0);
        print_message("turned %g, pitched %g: ", poses[k][0], poses[k][1]);
        assert_true(errors(e, s, &d, &t, 1) <= 0.08);
        free(s);
    }
    unlink(path);
    tool_free_mesh(&m);
}

/* The head frame faces the face: the import turns and tilts it to the direction the
 * points give (their mirror plane, and the pitch their lines up the face show), so a head
 * pitched 15 degrees down or up, or turned 25 and pitched -10, gets a frame whose z is
 * within 5 degrees of the mesh's own facing (+z turned and pitched as the test turned the
 * mesh), where the head frame alone keeps the mesh's pitch; an upright head's frame keeps
 * +z within 2 degrees. The head frame of both pitched heads already faces the face, so
 * the second look after the first tilt must find little left to tilt: measured from the
 * mesh's up instead of the tilted frame's axis, it undid the tilt (15 and 18 degrees
 * off). */
static void dlib_import_faces_the_frame_to_a_pitched_head(void **state)
{
    static const double poses[][2] = { { 0, 15 }, { 0, -15 }, { 25, -10 }, { 0, 0 } };
    fsp_mesh m;
    char path[128];
    int k, q;
    (void)state;
    if (!have_dlib() || !have_file(ICT_HEAD) || plain_pass_only())
        skip();
    assert_int_equal(tool_load_mesh(&m, ICT_HEAD), 0);
    snprintf(path, sizeof path, "%s/pitched.obj", g_dir);
    tool_detect_options = dlib_opts();
    for (k = 0; k < 4; k++) {
        tool_import_opts io = auto_window();
        tool_import_info info;
        fsp_scan *s;
        double a = poses[k][0] * 3.14159265358979323846 / 180, b = poses[k][1] * 3.14159265358979323846 / 180;
        double truth[3], c = 0, deg;
        truth[0] = sin(a);
        truth[1] = -sin(b) * cos(a);
        truth[2] = cos(b) * cos(a);
        assert_int_equal(lmtruth_write_transformed(path, &m, 1, poses[k][0], poses[k][1]), 0);
        io.quiet = 1;
        assert_non_null(s = tool_import(path, &io, &info));
        for (q = 0; q < 3; q++)
            c += info.frame.z[q] * truth[q];
        deg = acos(c > 1 ? 1 : c) * 180 / 3.14159265358979323846;
        print_message("turned %g, pitched %g: the frame's z %.1f degrees from the facing\n", poses[k][0],
                      poses[k][1], deg);
        assert_true(deg <= (k < 3 ? 5 : 2));
        free(s);
    }
    unlink(path);
    tool_free_mesh(&m);
}

/* Writes `m` as an OBJ at `path` with, when `torso`, a bust's shoulders and chest below
 * it: an elliptic tube 40 x 24 cm (the head's units are cm) from 2 to 30 cm below the
 * head's lowest vertex, its centre 6 cm behind the head's axis (ax, az), 128 angles x 15
 * rows, as many vertices as a scanned torso carries. The head's own vertices are kept. */
static void write_bust(const char *path, const fsp_mesh *m, int torso, double ax, double az)
{
    FILE *f = fopen(path, "w");
    double low = HUGE_VAL;
    int i, r, k;
    assert_non_null(f);
    for (i = 0; i < m->nvertices; i++) {
        fprintf(f, "v %.9g %.9g %.9g\n", m->positions[i][0], m->positions[i][1], m->positions[i][2]);
        low = m->positions[i][1] < low ? m->positions[i][1] : low;
    }
    for (i = 0; i < m->ntriangles; i++)
        fprintf(f, "f %u %u %u\n", m->triangles[i][0] + 1, m->triangles[i][1] + 1, m->triangles[i][2] + 1);
    if (torso) {
        for (r = 0; r < 15; r++)
            for (k = 0; k < 128; k++) {
                double th = 2 * 3.14159265358979323846 * k / 128;
                fprintf(f, "v %.9g %.9g %.9g\n", ax + 20 * sin(th), low - 2 - 2 * r, az - 6 + 12 * cos(th));
            }
        for (r = 0; r + 1 < 15; r++)
            for (k = 0; k < 128; k++) {
                int a = m->nvertices + 1 + r * 128 + k, b = m->nvertices + 1 + r * 128 + (k + 1) % 128;
                fprintf(f, "f %d %d %d\nf %d %d %d\n", a, a + 128, b, b, a + 128, b + 128);
            }
    }
    assert_int_equal(fclose(f), 0);
}

/* The distance between two frames' axes, across the first's y. */
static double axis_apart(const fsp_head_frame *a, const fsp_head_frame *b)
{
    double d[3], along = 0, sq = 0;
    int q;
    for (q = 0; q < 3; q++) {
        d[q] = b->origin[q] - a->origin[q];
        along += d[q] * a->y[q];
    }
    for (q = 0; q < 3; q++)
        sq += (d[q] - along * a->y[q]) * (d[q] - along * a->y[q]);
    return sqrt(sq);
}

/* A bust's shoulders and chest, far out from the head, pull a circle fit of every vertex
 * off the head's axis (here 0.3 eye distances back); the import takes the axis from the
 * head once the points show where it is: within 0.05 eye distances (3 mm) of the axis the
 * same head gets without the torso, facing the same way within 3 degrees. */
static void dlib_import_takes_the_axis_from_the_head_not_the_shoulders(void **state)
{
    tool_import_info head, bust;
    tool_import_opts io = auto_window();
    fsp_head_frame all;
    fsp_mesh m, b;
    fsp_scan *s;
    size_t wsize = fsp_head_frame_work_size(NULL);
    void *work;
    double eye = 0, pulled, apart, c = 0;
    char path[128];
    int q;
    (void)state;
    if (!have_dlib() || !have_file(ICT_HEAD) || plain_pass_only())
        skip();
    assert_int_equal(tool_load_mesh(&m, ICT_HEAD), 0);
    snprintf(path, sizeof path, "%s/bust.obj", g_dir);
    tool_detect_options = dlib_opts();
    io.quiet = 1;
    write_bust(path, &m, 0, 0, 0);
    assert_non_null(s = tool_import(path, &io, &head));
    free(s);
    for (q = 0; q < 3; q++)
        eye += (head.coarse_det.found.xyz[1][q] - head.coarse_det.found.xyz[0][q]) *
               (head.coarse_det.found.xyz[1][q] - head.coarse_det.found.xyz[0][q]);
    eye = sqrt(eye);
    assert_true(eye > 5 && eye < 8); /* cm */
    write_bust(path, &m, 1, head.frame.origin[0], head.frame.origin[2]);
    assert_int_equal(tool_load_mesh(&b, path), 0);
    assert_non_null(work = malloc(wsize));
    assert_int_equal(fsp_head_frame_find(&all, &b, NULL, work, wsize, NULL), FSP_OK);
    free(work);
    tool_free_mesh(&b);
    pulled = axis_apart(&head.frame, &all) / eye;
    assert_non_null(s = tool_import(path, &io, &bust));
    free(s);
    apart = axis_apart(&head.frame, &bust.frame) / eye;
    for (q = 0; q < 3; q++)
        c += head.frame.z[q] * bust.frame.z[q];
    print_message("the torso pulls a fit of every vertex %.3f eye distances off the head's axis; the import's "
                  "axis is %.3f from it, its z %.1f degrees from the head's\n", pulled, apart,
                  acos(c > 1 ? 1 : c) * 180 / 3.14159265358979323846);
    assert_true(pulled >= 0.15); /* the case guards something */
    assert_true(apart <= 0.05);
    assert_true(c >= cos(3 * 3.14159265358979323846 / 180));
    unlink(path);
    tool_free_mesh(&m);
}

/* The grid an import made starts from the view its coarse grid's points gave: one
 * direction drawn (the final view and its companions) where the detection without that
 * guide draws two or more, the points within the
 * targets and within 0.05 eye distances of the unguided ones (two views' scatter of
 * dlib's points); a grid changed after the import (one sample moved) is not taken for the
 * guide's. */
static void dlib_follows_the_imports_guide_only_on_its_grid(void **state)
{
    lmtruth t;
    tool_detection g, u, c;
    tool_detect_opts o = dlib_opts();
    fsp_scan *s;
    double e[5], eye, worst = 0, keep;
    int f, i = 0;
    (void)state;
    if (!have_dlib() || !have_file(ICT_HEAD) || plain_pass_only())
        skip();
    s = ict_head(&t, ICT_HEAD);
    assert_int_equal(tool_detect(&g, s, &o, ICT_HEAD), 0);
    assert_int_equal(g.views, TOOL_DLIB_PICTURES); /* one direction: the view and its companion */
    assert_true(errors(e, s, &g, &t, 1) <= 0.08);
    eye = lmtruth_eye_distance(s, &t.lm);
    while (!s->valid[i])
        i++;
    keep = s->xyz[i][0];
    s->xyz[i][0] += 1e-6 * eye;
    assert_int_equal(tool_detect(&c, s, &o, ICT_HEAD), 0);
    assert_true(c.views >= 2);
    s->xyz[i][0] = keep;
    tool_detect_guide(NULL, NULL);
    assert_int_equal(tool_detect(&u, s, &o, ICT_HEAD), 0);
    assert_true(u.views >= 2);
    for (f = 0; f < 5; f++) {
        double r = f < 4 ? g.found.lm.row[f] : g.found.nose_row, cc = f < 4 ? g.found.lm.col[f] : g.found.nose_col;
        double r0 = f < 4 ? u.found.lm.row[f] : u.found.nose_row, c0 = f < 4 ? u.found.lm.col[f] : u.found.nose_col;
        double mv = lmtruth_point_distance(s, r, cc, r0, c0) / eye;
        worst = mv > worst ? mv : worst;
    }
    print_message("guided against unguided: at most %.3f eye distances apart\n", worst);
    assert_true(worst <= 0.05);
    free(s);
}

/* The final points are the per-point median of the searches of the final view, its
 * companion (another light, the face smaller) and their mirrors: on the shipped head every
 * search shows the face; the first is the picture a one-view detection sees (the same
 * points, exactly); each reported point is the median of the searches' points, computed
 * here by sorting; the smaller picture's and the mirrors' points, mapped to the final
 * view's picture, land on the same face (within 3 pixels on average: a wrong scale about
 * the centre, or a mirror's point not mapped back, would put them tens of pixels off); and
 * the others are other searches (their points are not all the first view's). */
static void dlib_final_points_are_the_median_of_the_views(void **state)
{
    lmtruth t;
    tool_detection d, one;
    tool_detect_opts o = dlib_opts();
    fsp_scan *s;
    double moved = 0, mapped = 0;
    int k, q, v, n = 0;
    (void)state;
    if (!have_dlib() || !have_file(ICT_HEAD) || plain_pass_only())
        skip();
    s = ict_head(&t, ICT_HEAD);
    test_poison(&d, sizeof d);
    test_poison(&one, sizeof one);
    assert_int_equal(tool_detect(&d, s, &o, ICT_HEAD), 0);
    o.one_view = 1;
    assert_int_equal(tool_detect(&one, s, &o, ICT_HEAD), 0);
    print_message("views: %d (median of %d), one view: %d (median of %d)\n", d.views, d.median_of, one.views,
                  one.median_of);
    assert_int_equal(d.median_of, TOOL_DLIB_VIEWS);
    assert_int_equal(one.median_of, 1);
    assert_int_equal(d.views, one.views + TOOL_DLIB_PICTURES - 1);
    for (k = 0; k < 68; k++)
        for (q = 0; q < 2; q++) {
            double x[TOOL_DLIB_VIEWS], m;
            int a, b;
            assert_near(d.views68[0][k][q], one.px68[k][q], 1e-9);
            for (v = 0; v < TOOL_DLIB_VIEWS; v++)
                x[v] = d.views68[v][k][q];
            for (a = 0; a < TOOL_DLIB_VIEWS; a++) /* insertion sort */
                for (b = a; b > 0 && x[b - 1] > x[b]; b--) {
                    m = x[b];
                    x[b] = x[b - 1];
                    x[b - 1] = m;
                }
            m = TOOL_DLIB_VIEWS % 2 ? x[TOOL_DLIB_VIEWS / 2] : 0.5 * (x[TOOL_DLIB_VIEWS / 2 - 1] + x[TOOL_DLIB_VIEWS / 2]);
            assert_near(d.px68[k][q], m, 1e-9);
            for (v = 1; v < TOOL_DLIB_VIEWS; v++) {
                double dv = fabs(d.views68[v][k][q] - d.views68[0][k][q]);
                moved = dv > moved ? dv : moved;
                mapped += dv;
                n++;
            }
        }
    mapped /= n;
    print_message("companions against the first view: mean %.2f px, largest %.2f px\n", mapped, moved);
    assert_true(mapped <= 3);
    assert_true(moved >= 0.5);
    free(s);
}

/* A grey picture of `s` as the detector's views see it (orthographic from +z, the mesh's
 * facing; Lambert shading, the light 40 degrees above the view direction; the valid
 * samples' extent 90 % of the side), drawn here with a renderer of its own. 0 or -1. */
static int front_picture(unsigned char *grey, int side, const fsp_scan *s)
{
    fsp_renderer *r = NULL;
    fsp_renderer_desc rd;
    fsp_scene sc;
    fsp_image img;
    fsp_diag diag = { 0, 0, -1, "", "" };
    float *rgba = malloc((size_t)side * (size_t)side * 4 * sizeof *rgba);
    float *z = malloc((size_t)side * (size_t)side * sizeof *z);
    double lo[3] = { HUGE_VAL, HUGE_VAL, HUGE_VAL }, hi[3] = { -HUGE_VAL, -HUGE_VAL, -HUGE_VAL };
    int i, k, rc = -1;
    memset(&rd, 0, sizeof rd);
    rd.width = rd.height = side;
    rd.pixels = FSP_PIXEL_F32;
    if (!rgba || !z || fsp_renderer_create(&r, &rd, &diag) != FSP_OK)
        goto done;
    for (i = 0; i < s->rows * s->cols; i++)
        for (k = 0; s->valid[i] && k < 3; k++) {
            lo[k] = s->xyz[i][k] < lo[k] ? s->xyz[i][k] : lo[k];
            hi[k] = s->xyz[i][k] > hi[k] ? s->xyz[i][k] : hi[k];
        }
    memset(&sc, 0, sizeof sc);
    sc.scan = s;
    sc.scan_only = 1;
    sc.lambert = 1;
    sc.skin[0] = sc.skin[1] = sc.skin[2] = 0.8f;
    for (k = 0; k < 3; k++)
        sc.camera.target[k] = 0.5 * (lo[k] + hi[k]);
    sc.camera.x[0] = sc.camera.y[1] = sc.camera.z[2] = 1;
    sc.camera.radius = 0.5 * (hi[0] - lo[0] > hi[1] - lo[1] ? hi[0] - lo[0] : hi[1] - lo[1]) / 0.9;
    sc.camera.ortho = 1;
    img.width = img.height = side;
    img.kind = FSP_PIXEL_F32;
    img.rgba = rgba;
    img.z = z;
    if (fsp_renderer_draw(r, &sc, NULL, &diag) != FSP_OK || fsp_renderer_read(r, &img, NULL) != FSP_OK)
        goto done;
    for (i = 0; i < side * side; i++) {
        double g = 0;
        for (k = 0; k < 3; k++) {
            double c = rgba[4 * i + k] < 0 ? 0 : rgba[4 * i + k] > 1 ? 1 : rgba[4 * i + k];
            g += (k == 0 ? 0.299 : k == 1 ? 0.587 : 0.114) * (double)(unsigned char)(255 * c + 0.5);
        }
        grey[i] = (unsigned char)(g + 0.5);
    }
    rc = 0;
done:
    if (r)
        fsp_renderer_destroy(r);
    free(rgba);
    free(z);
    return rc;
}

/* The iBUG 300-W markup's mirror partner of point k, from the markup's runs (each run goes
 * the other way on the other side): jaw 0-16 ear to ear; brows 17-21 / 22-26 from outside
 * in / inside out; nose 27-30 the bridge, 31-35 the base from right to left; eyes 36-41 /
 * 42-47 from the outer / inner corner over the upper lid (36 mirrors 45, 39 mirrors 42),
 * lower lids 40, 41 / 47, 46; lips 48-54 corner to corner over the top, 55-59 back along
 * the bottom, 60-64 and 65-67 the same inside. */
static int ibug_partner(int k)
{
    if (k <= 16)
        return 16 - k;
    if (k <= 26)
        return 43 - k;
    if (k <= 30)
        return k;
    if (k <= 35)
        return 66 - k;
    if (k <= 39)
        return 81 - k;
    if (k <= 41)
        return 87 - k;
    if (k <= 45)
        return 81 - k;
    if (k <= 47)
        return 87 - k;
    if (k <= 54)
        return 102 - k;
    if (k <= 59)
        return 114 - k;
    if (k <= 64)
        return 124 - k;
    return 132 - k;
}

/* tool_dlib_find_mirrored: on a front picture of the shipped head, exactly dlib's search of
 * the picture mirrored here (x -> side - 1 - x) with each point relabelled by the markup's
 * partner (ibug_partner, from the markup's runs, not the wrapper's table): the box and
 * the score too; and the face is the picture's own: its points within 3 pixels of the
 * unmirrored search's on average, the subject's right eye (36) at the picture's left. */
static void dlib_mirrored_search_is_the_flipped_pictures_relabelled(void **state)
{
    enum { SIDE = 512 };
    static unsigned char grey[SIDE * SIDE], flip[SIDE * SIDE];
    tool_dlib_face plain, flipped, mirrored;
    tool_dlib *d;
    lmtruth t;
    fsp_scan *s;
    char err[600];
    double mean = 0;
    int x, y, k;
    (void)state;
    if (!have_dlib() || !have_file(ICT_HEAD) || plain_pass_only())
        skip();
    s = ict_head(&t, ICT_HEAD);
    assert_int_equal(front_picture(grey, SIDE, s), 0);
    for (y = 0; y < SIDE; y++)
        for (x = 0; x < SIDE; x++)
            flip[y * SIDE + x] = grey[y * SIDE + SIDE - 1 - x];
    assert_non_null(d = tool_dlib_open(NULL, err, sizeof err));
    test_poison(&mirrored, sizeof mirrored);
    assert_int_equal(tool_dlib_find(d, grey, SIDE, SIDE, &plain, err, sizeof err), 1);
    assert_int_equal(tool_dlib_find(d, flip, SIDE, SIDE, &flipped, err, sizeof err), 1);
    assert_int_equal(tool_dlib_find_mirrored(d, grey, SIDE, SIDE, &mirrored, err, sizeof err), 1);
    assert_near(mirrored.score, flipped.score, 0);
    assert_near(mirrored.box[0], SIDE - 1 - flipped.box[2], 0);
    assert_near(mirrored.box[2], SIDE - 1 - flipped.box[0], 0);
    assert_near(mirrored.box[1], flipped.box[1], 0);
    assert_near(mirrored.box[3], flipped.box[3], 0);
    for (k = 0; k < 68; k++) {
        int m = ibug_partner(k);
        assert_int_equal(ibug_partner(m), k);
        assert_near(mirrored.pts[m][0], SIDE - 1 - flipped.pts[k][0], 0);
        assert_near(mirrored.pts[m][1], flipped.pts[k][1], 0);
        mean += hypot(mirrored.pts[k][0] - plain.pts[k][0], mirrored.pts[k][1] - plain.pts[k][1]) / 68;
    }
    print_message("score %.2f, mirrored %.2f; the mirrored search's points %.2f px from the picture's on average\n",
                  plain.score, mirrored.score, mean);
    assert_true(mean <= 3);
    assert_true(mirrored.pts[36][0] < mirrored.pts[45][0] && plain.pts[36][0] < plain.pts[45][0]);
    tool_dlib_close(d);
    free(s);
}

/* The wrapper reads the shape model itself and runs the cascade over flat arrays (a
 * fifth of dlib's load): its points are those of dlib's own shape_predictor, deserialised
 * by dlib from the same file, to the pixel, on the head's front view for the face found
 * and nine boxes about the middle (other sizes and places: every branch, pixels off the
 * picture). */
static void dlib_wrappers_model_gives_dlibs_own_points(void **state)
{
    enum { SIDE = 512 };
    static unsigned char grey[SIDE * SIDE];
    tool_dlib *d;
    lmtruth t;
    fsp_scan *s;
    char err[600] = "";
    int boxes = -1, differ = -1;
    (void)state;
    if (!have_dlib() || !have_file(ICT_HEAD) || plain_pass_only())
        skip();
    s = ict_head(&t, ICT_HEAD);
    assert_int_equal(front_picture(grey, SIDE, s), 0);
    assert_non_null(d = tool_dlib_open(NULL, err, sizeof err));
    assert_int_equal(tool_dlib_check_reference(d, grey, SIDE, SIDE, &boxes, &differ, err, sizeof err), 0);
    print_message("%d boxes, %d of their %d points differ from dlib's own predictor\n", boxes, differ, 68 * boxes);
    assert_true(boxes >= 10); /* the face and the nine */
    assert_int_equal(differ, 0);
    /* d stays open: a handle keeps its model when another path's model replaces it in the
     * store (below) */
    /* A model the wrapper's reader declines (a byte after it, which dlib's reader leaves
     * unread) comes through dlib's own reader and the same points. */
    {
        tool_dlib *d0 = d;
        char path[128];
        FILE *in = fopen(tool_dlib_model_path(), "rb"), *out;
        static char buf[1 << 16];
        size_t n;
        snprintf(path, sizeof path, "%s/trailing.dat", g_dir);
        assert_non_null(in);
        assert_non_null(out = fopen(path, "wb"));
        while ((n = fread(buf, 1, sizeof buf, in)) > 0)
            assert_int_equal(fwrite(buf, 1, n, out), n);
        fputc(0, out);
        fclose(in);
        assert_int_equal(fclose(out), 0);
        assert_non_null(d = tool_dlib_open(path, err, sizeof err));
        boxes = differ = -1;
        assert_int_equal(tool_dlib_check_reference(d, grey, SIDE, SIDE, &boxes, &differ, err, sizeof err), 0);
        assert_true(boxes >= 10);
        assert_int_equal(differ, 0);
        tool_dlib_close(d);
        /* the handle opened before the switch still predicts with its own model (the
         * reference reads the default model's file) */
        boxes = differ = -1;
        assert_int_equal(tool_dlib_check_reference(d0, grey, SIDE, SIDE, &boxes, &differ, err, sizeof err), 0);
        assert_true(boxes >= 10);
        assert_int_equal(differ, 0);
        tool_dlib_close(d0);
        unlink(path);
        /* the process's other tests use the default model again */
        assert_non_null(d = tool_dlib_open(NULL, err, sizeof err));
        tool_dlib_close(d);
    }
    free(s);
}

/* The view's direction comes from the points' mirror plane: two of its 21 pairs wrong by
 * tens of degrees (the inner lips 61 and 67 carried an eye distance deep, as the depth
 * buffer does when it sees between closed lips into a mouth) leave its turn where the
 * right points put it, within half a degree (the guide's points give the view, so the
 * same grid with and without the two wrong points compares the two directions). */
static void dlib_view_direction_ignores_two_points_carried_into_the_mouth(void **state)
{
    lmtruth t;
    tool_detection d, g, w;
    tool_detect_opts o = dlib_opts();
    fsp_scan *s;
    double eye, yg, yw;
    (void)state;
    if (!have_dlib() || !have_file(ICT_HEAD))
        skip();
    s = ict_head(&t, ICT_HEAD);
    tool_detect_guide(NULL, NULL);
    assert_int_equal(tool_detect(&d, s, &o, ICT_HEAD), 0);
    eye = lmtruth_eye_distance(s, &t.lm);
    tool_detect_guide(&d, s);
    assert_int_equal(tool_detect(&g, s, &o, ICT_HEAD), 0);
    d.p68[61][4] -= eye;
    d.p68[67][4] -= eye;
    tool_detect_guide(&d, s);
    assert_int_equal(tool_detect(&w, s, &o, ICT_HEAD), 0);
    tool_detect_guide(NULL, NULL);
    assert_int_equal(g.views, TOOL_DLIB_PICTURES);
    assert_int_equal(w.views, TOOL_DLIB_PICTURES);
    yg = atan2(g.view_dir[0], g.view_dir[2]) * 180 / 3.14159265358979323846;
    yw = atan2(w.view_dir[0], w.view_dir[2]) * 180 / 3.14159265358979323846;
    print_message("the view's turn: %.2f degrees from the right points, %.2f with two carried into the mouth\n", yg,
                  yw);
    assert_true(fabs(yw - yg) <= 0.5);
    free(s);
}

/* quick: the face's direction from the first view that shows a face alone, without the
 * full detection's final view and its companions: on the upright head imported as a whole turn (the grid's own
 * front, from its rows and columns, looks 4.7 degrees down on it) within 3 degrees of the
 * mesh's facing (+z). */
static void dlib_quick_gives_the_full_detections_direction_from_one_view_fewer(void **state)
{
    tool_import_opts io;
    tool_detection q, d;
    tool_detect_opts o = dlib_opts();
    fsp_mesh m;
    fsp_scan *s;
    double cd = 0, cz;
    char path[128];
    int k;
    (void)state;
    if (!have_dlib() || !have_file(ICT_HEAD) || plain_pass_only())
        skip();
    assert_int_equal(tool_load_mesh(&m, ICT_HEAD), 0);
    snprintf(path, sizeof path, "%s/quick.obj", g_dir);
    assert_int_equal(lmtruth_write_transformed(path, &m, 1, 0, 0), 0);
    tool_free_mesh(&m);
    memset(&io, 0, sizeof io);
    io.region = TOOL_REGION_WHOLE;
    io.rows = io.cols = 200;
    io.quiet = 1;
    assert_non_null(s = tool_import(path, &io, NULL));
    o.quick = 1;
    assert_int_equal(tool_detect(&q, s, &o, path), 0);
    o.quick = 0;
    assert_int_equal(tool_detect(&d, s, &o, path), 0);
    for (k = 0; k < 3; k++)
        cd += q.view_dir[k] * d.view_dir[k];
    cz = q.view_dir[2];
    print_message("views: quick %d, full %d; %.1f degrees from +z, %.1f from the full detection's\n", q.views,
                  d.views, acos(cz > 1 ? 1 : cz) * 180 / 3.14159265358979323846,
                  acos(cd > 1 ? 1 : cd) * 180 / 3.14159265358979323846);
    assert_int_equal(q.views + TOOL_DLIB_PICTURES, d.views); /* the final view and its companion */
    assert_true(cz >= cos(3 * 3.14159265358979323846 / 180));
    unlink(path);
    free(s);
}

/* refine: the core's refinement moves only the features asked for. With the mouth named,
 * the eyes and the nose tip stay exactly where dlib put them, the mouth corners are the
 * refinement's own points (fsp_landmarks_refine from the same seeds), and they stay within
 * the targets against the model's vertices. */
static void dlib_refines_only_the_features_named(void **state)
{
    lmtruth t;
    tool_detection d0, d1;
    tool_detect_opts o = dlib_opts();
    fsp_scan *s;
    double e[5];
    int f;
    (void)state;
    if (!have_dlib() || !have_file(ICT_HEAD) || plain_pass_only())
        skip();
    s = ict_head(&t, ICT_HEAD);
    tool_detect_guide(NULL, NULL);
    assert_int_equal(tool_detect(&d0, s, &o, ICT_HEAD), 0);
    o.refine = TOOL_REFINE_MOUTH;
    assert_int_equal(tool_detect(&d1, s, &o, ICT_HEAD), 0);
    for (f = 0; f < 2; f++) {
        assert_true(d1.found.lm.row[f] == d0.found.lm.row[f]);
        assert_true(d1.found.lm.col[f] == d0.found.lm.col[f]);
    }
    assert_true(d1.found.nose_row == d0.found.nose_row && d1.found.nose_col == d0.found.nose_col);
    {
        fsp_landmarks_seed seed;
        fsp_landmarks_detect_desc desc;
        fsp_landmarks_found got;
        fsp_diag diag = { 0, 0, -1, "", "" };
        size_t size = fsp_landmarks_detect_work_size(s->rows, s->cols);
        void *work = malloc(size);
        assert_non_null(work);
        memset(&seed, 0, sizeof seed);
        memset(&desc, 0, sizeof desc);
        for (f = 0; f < FSP_FEATURE_COUNT; f++) {
            seed.row[f] = d0.found.lm.row[f];
            seed.col[f] = d0.found.lm.col[f];
        }
        seed.row[FSP_FEATURE_COUNT] = d0.found.nose_row;
        seed.col[FSP_FEATURE_COUNT] = d0.found.nose_col;
        assert_int_equal(fsp_landmarks_refine(&got, s, &seed, &desc, work, size, &diag), FSP_OK);
        free(work);
        for (f = 2; f < 4; f++) {
            double r = got.confidence[f] > 0 ? got.lm.row[f] : d0.found.lm.row[f];
            double c = got.confidence[f] > 0 ? got.lm.col[f] : d0.found.lm.col[f];
            assert_near(d1.found.lm.row[f], r, 1e-3);
            assert_near(d1.found.lm.col[f], c, 1e-3);
        }
    }
    print_message("mouth refined: ");
    assert_true(errors(e, s, &d1, &t, 1) <= 0.08);
    free(s);
}

/* Fran on her own 49 x 45 grid: with her colour within the target (0.10); grey, where
 * the shading alone shows her eyes, within 0.20. */
static void dlib_finds_frans_points_with_and_without_colour(void **state)
{
    lmtruth t;
    tool_detection d;
    tool_detect_opts o = dlib_opts();
    fsp_scan *s;
    double e[5];
    (void)state;
    if (!have_dlib() || !have_file("data/fran/fran.fsl"))
        skip();
    s = lmtruth_fran(&t, "data/fran");
    assert_non_null(s);
    assert_int_equal(s->has_color, 1);
    assert_int_equal(tool_detect(&d, s, &o, "fran"), 0);
    assert_true(errors(e, s, &d, &t, 0) <= 0.10);
    o.no_color = 1;
    assert_int_equal(tool_detect(&d, s, &o, "fran"), 0);
    assert_true(errors(e, s, &d, &t, 0) <= 0.20);
    free(s);
}

/* The companions' pictures are searched on a second thread beside the drawing one; the
 * serial path (where the thread cannot start) searches them on the drawing thread. Both
 * give the same detection, byte for byte: the points, each view's points in the final
 * picture, the confidences, the score and the views counted. On Fran (her 49 x 45 grid,
 * with colour and grey: the sanitizer pass runs these too) and on the shipped ICT head,
 * whose every companion shows the face (so the threads' answers all reach the median).
 * Left to itself the drawing thread takes every search the second thread has not begun,
 * so a search still running on the second thread when the answers are read is rare: a
 * missing join passed here. A third run sets FSP_TEST_SIDE_SEARCHES (detect.c's hook: the
 * drawing thread takes none), so every search is the second thread's, and answers read
 * before its join are "not searched" on every run. */
static void same_detection(const tool_detection *a, const tool_detection *b)
{
    assert_int_equal(a->median_of, b->median_of);
    assert_int_equal(a->views, b->views);
    assert_memory_equal(a->views68, b->views68, (size_t)a->median_of * sizeof a->views68[0]);
    assert_memory_equal(a->px68, b->px68, sizeof a->px68);
    assert_memory_equal(a->p68, b->p68, sizeof a->p68);
    assert_memory_equal(a->conf68, b->conf68, sizeof a->conf68);
    assert_memory_equal(&a->found, &b->found, sizeof a->found);
    assert_memory_equal(&a->score, &b->score, sizeof a->score);
}

/* tool_detect with the second thread taking every search (FSP_TEST_SIDE_SEARCHES). */
static int detect_on_the_side(tool_detection *d, const fsp_scan *s, const tool_detect_opts *o, const char *what)
{
    int r;
    assert_int_equal(setenv("FSP_TEST_SIDE_SEARCHES", "1", 1), 0);
    r = tool_detect(d, s, o, what);
    assert_int_equal(unsetenv("FSP_TEST_SIDE_SEARCHES"), 0);
    return r;
}

static void dlib_companions_on_a_second_thread_give_the_serial_points(void **state)
{
    lmtruth t;
    tool_detection par, ser, side;
    tool_detect_opts o = dlib_opts();
    fsp_scan *s;
    int grey;
    (void)state;
    if (!have_dlib() || !have_file("data/fran/fran.fsl"))
        skip();
    s = lmtruth_fran(&t, "data/fran");
    assert_non_null(s);
    for (grey = 0; grey < 2; grey++) {
        o.no_color = grey;
        o.serial = 0;
        test_poison(&par, sizeof par);
        test_poison(&ser, sizeof ser);
        test_poison(&side, sizeof side);
        assert_int_equal(tool_detect(&par, s, &o, "fran"), 0);
        assert_int_equal(detect_on_the_side(&side, s, &o, "fran"), 0);
        o.serial = 1;
        assert_int_equal(tool_detect(&ser, s, &o, "fran"), 0);
        print_message("fran%s: median of %d views, %d drawn\n", grey ? " (grey)" : "", par.median_of, par.views);
        assert_true(par.median_of >= 2);
        same_detection(&par, &ser);
        same_detection(&side, &ser);
    }
    free(s);
    if (!have_file(ICT_HEAD) || plain_pass_only())
        return;
    s = ict_head(&t, ICT_HEAD);
    o = dlib_opts();
    assert_int_equal(tool_detect(&par, s, &o, ICT_HEAD), 0);
    assert_int_equal(detect_on_the_side(&side, s, &o, ICT_HEAD), 0);
    o.serial = 1;
    assert_int_equal(tool_detect(&ser, s, &o, ICT_HEAD), 0);
    assert_int_equal(par.median_of, TOOL_DLIB_VIEWS);
    same_detection(&par, &ser);
    same_detection(&side, &ser);
    free(s);
}

/* Eye openings as holes: the scanner's rays there reach deep inside the head. The view
 * looks into them; the lid points must stay on the surface around the opening. */
static void dlib_keeps_the_points_of_eyes_modelled_as_holes_on_the_surface(void **state)
{
    lmtruth t;
    tool_detection d;
    tool_detect_opts o = dlib_opts();
    fsp_scan *s, *orig;
    double eye, e[5], centre[2][3];
    int i, k, q, side, moved = 0;
    (void)state;
    if (!have_dlib() || !have_file(ICT_HEAD) || plain_pass_only())
        skip();
    s = ict_head(&t, ICT_HEAD);
    orig = tool_scan_new(s->rows, s->cols);
    assert_non_null(orig);
    assert_ok(fsp_scan_copy(orig, s), NULL);
    eye = lmtruth_eye_distance(s, &t.lm);
    for (side = 0; side < 2; side++)
        assert_int_equal(fsp_scan_point(s, t.lm.row[side], t.lm.col[side], centre[side]), 1);
    /* an opening 0.5 x 0.16 eye distances around each true eye centre (in the head frame:
     * x across, y up), pushed 0.6 eye distances towards the axis */
    for (i = 0; i < s->rows * s->cols; i++) {
        double *p = s->xyz[i], r = sqrt(p[0] * p[0] + p[2] * p[2]);
        if (!s->valid[i] || r <= 0)
            continue;
        for (side = 0; side < 2; side++)
            if (fabs(p[0] - centre[side][0]) < 0.25 * eye && fabs(p[1] - centre[side][1]) < 0.08 * eye &&
                p[2] > centre[side][2] - 0.2 * eye) {
                double f = (r - 0.6 * eye) / r;
                p[0] *= f;
                p[2] *= f;
                moved++;
                break;
            }
    }
    assert_true(moved > 50);
    assert_int_equal(tool_detect(&d, s, &o, "holes"), 0);
    assert_true(errors(e, orig, &d, &t, 1) <= 0.10); /* measured on the surface before the holes */
    /* the eye contour (36-47): at the depth of the rim round the opening (within 0.25 eye
     * distances of the surface before), not on its
     * floor 0.6 behind */
    for (k = 36; k < 48; k++) {
        double p[3], dist = 0;
        assert_int_equal(fsp_scan_point(orig, d.p68[k][0], d.p68[k][1], p), 1);
        for (q = 0; q < 3; q++)
            dist += (d.p68[k][2 + q] - p[q]) * (d.p68[k][2 + q] - p[q]);
        assert_true(sqrt(dist) <= 0.25 * eye);
    }
    free(orig);
    free(s);
}

/* A mesh written in the test folder from an awk-free generator: NAME.obj. */
static void write_nonface(const char *path, int kind)
{
    FILE *f = fopen(path, "w");
    int i, j, n = 48;
    assert_non_null(f);
    if (kind == 2) { /* a cube */
        fprintf(f, "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n");
        fprintf(f, "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n");
    } else {
        test_rng rng = { 12345 };
        double bump[6][4];
        for (i = 0; i < 6; i++) {
            for (j = 0; j < 3; j++)
                bump[i][j] = test_rng_uniform(&rng, -1, 1);
            bump[i][3] = test_rng_uniform(&rng, 0.1, 0.3);
        }
        for (i = 0; i <= n; i++)
            for (j = 0; j < n; j++) {
                double u = 3.14159265358979 * i / n, v = 2 * 3.14159265358979 * j / n, p[3];
                if (kind == 0) { /* a blob: a sphere with six bumps */
                    double r = 1;
                    int b;
                    p[0] = sin(u) * cos(v);
                    p[1] = cos(u);
                    p[2] = sin(u) * sin(v);
                    for (b = 0; b < 6; b++) {
                        double dd = (p[0] - bump[b][0]) * (p[0] - bump[b][0]) + (p[1] - bump[b][1]) * (p[1] - bump[b][1]) +
                                    (p[2] - bump[b][2]) * (p[2] - bump[b][2]);
                        r += bump[b][3] * exp(-dd / 0.2);
                    }
                    fprintf(f, "v %.9g %.9g %.9g\n", r * p[0], r * p[1], r * p[2]);
                } else { /* a torus lying flat: its axis along y, the mesh's up */
                    double a = 2 * u;
                    fprintf(f, "v %.9g %.9g %.9g\n", (1 + 0.4 * cos(a)) * cos(v), 0.4 * sin(a) + 0 * (1 + 0.4 * cos(a)),
                            (1 + 0.4 * cos(a)) * sin(v));
                }
            }
        for (i = 0; i < n; i++)
            for (j = 0; j < n; j++) {
                int a = i * n + j + 1, b = i * n + (j + 1) % n + 1, c = (i + 1) * n + j + 1, d = (i + 1) * n + (j + 1) % n + 1;
                fprintf(f, "f %d %d %d\nf %d %d %d\n", a, c, b, b, c, d);
            }
    }
    assert_int_equal(fclose(f), 0);
}

/* A blob, a torus, a cube: no face, so no points (import --region auto fails too). */
static void dlib_refuses_non_faces(void **state)
{
    static const char *const names[] = { "blob", "torus", "cube" };
    int k;
    (void)state;
    if (!have_dlib())
        skip();
    /* under the sanitizers the blob alone: the torus and the cube take the same path */
    for (k = 0; k < (sanitized() ? 1 : 3); k++) {
        char path[128];
        tool_import_opts o;
        tool_detection d;
        tool_detect_opts dop = dlib_opts();
        fsp_scan *s;
        snprintf(path, sizeof path, "%s/%s.obj", g_dir, names[k]);
        write_nonface(path, k);
        memset(&o, 0, sizeof o);
        o.region = TOOL_REGION_WHOLE;
        tool_detect_options = dlib_opts();
        s = tool_import(path, &o, NULL);
        if (s) {
            assert_int_equal(tool_detect(&d, s, &dop, path), -1);
            free(s);
        } else {
            print_message("%s: the head scanner refuses it already\n", names[k]);
        }
        o.region = TOOL_REGION_AUTO;
        s = tool_import(path, &o, NULL);
        assert_null(s);
        unlink(path);
    }
}

/* The wrapper's errors: a missing model, and a file that is not one. */
static void dlib_wrapper_names_a_missing_or_corrupt_model(void **state)
{
    char err[600], path[128];
    FILE *f;
    int i;
    (void)state;
    if (!tool_detector_have_dlib()) {
        print_message("skip: this build has no dlib\n");
        skip();
    }
    err[0] = 0;
    assert_null(tool_dlib_open("/nonexistent/shape_predictor.dat", err, sizeof err));
    assert_non_null(strstr(err, "/nonexistent/shape_predictor.dat"));
    assert_non_null(strstr(err, "cannot be opened"));
    snprintf(path, sizeof path, "%s/corrupt.dat", g_dir);
    f = fopen(path, "wb");
    assert_non_null(f);
    for (i = 0; i < 4096; i++)
        fputc((i * 131 + 7) & 0xff, f);
    assert_int_equal(fclose(f), 0);
    err[0] = 0;
    assert_null(tool_dlib_open(path, err, sizeof err));
    assert_non_null(strstr(err, path));
    assert_non_null(strstr(err, "not a dlib shape predictor model"));
    f = fopen(path, "wb"); /* empty */
    assert_non_null(f);
    assert_int_equal(fclose(f), 0);
    err[0] = 0;
    assert_null(tool_dlib_open(path, err, sizeof err));
    assert_non_null(strstr(err, "not a dlib shape predictor model"));
    unlink(path);
}

/* The model cut short anywhere (in its header, its first tree, its leaves, before its
 * last byte) is refused with the wrapper's message, by its reader and then by dlib's. */
static void dlib_wrapper_refuses_a_model_cut_short(void **state)
{
    static char buf[1 << 16];
    char err[600], path[128];
    FILE *in, *out;
    long size, cut[5];
    int k;
    (void)state;
    if (!have_dlib() || plain_pass_only())
        skip();
    in = fopen(tool_dlib_model_path(), "rb");
    assert_non_null(in);
    assert_int_equal(fseek(in, 0, SEEK_END), 0);
    size = ftell(in);
    assert_true(size > 1000000);
    cut[0] = 1;
    cut[1] = 100;
    cut[2] = 5000;
    cut[3] = size / 2;
    cut[4] = size - 1;
    snprintf(path, sizeof path, "%s/short.dat", g_dir);
    for (k = 0; k < 5; k++) {
        long left = cut[k];
        assert_int_equal(fseek(in, 0, SEEK_SET), 0);
        assert_non_null(out = fopen(path, "wb"));
        while (left > 0) {
            size_t n = fread(buf, 1, left < (long)sizeof buf ? (size_t)left : sizeof buf, in);
            assert_true(n > 0);
            assert_int_equal(fwrite(buf, 1, n, out), n);
            left -= (long)n;
        }
        assert_int_equal(fclose(out), 0);
        err[0] = 0;
        assert_null(tool_dlib_open(path, err, sizeof err));
        print_message("cut at %ld of %ld bytes: %.90s\n", cut[k], size, err);
        assert_non_null(strstr(err, "not a dlib shape predictor model"));
    }
    fclose(in);
    unlink(path);
}

/* ---- shape-model files written here: values no model has, shapes that run away ----
 * dlib's serialisation (dlib/serialize.h), written here apart from the wrapper's reader:
 * an integer is a byte with its length (0x80: negative) and its bytes, least significant
 * first; a float is a mantissa and a base-2 exponent so (dlib's float_details: the
 * exponent 32000 is +inf, 32001 -inf, 32002 NaN). The model: 68 points, `ncasc` cascades
 * of `ntrees` trees of one split and two leaves (both the same step, so the picture does
 * not choose), two feature pixels a cascade (from points 1 and 2). */
enum { SPEC_NONE, SPEC_MEAN, SPEC_THRESH, SPEC_LEAF, SPEC_DELTA };

typedef struct {
    double mean[136], leaf[136], delta[4], thresh;
    int ncasc, ntrees;
    long split[2], anchor[2]; /* each split's feature pixels, the feature pixels' points */
    int nleaves;              /* leaves a tree (2: a full tree of its one split) */
    int field, index; /* the field's value `index` (from 0, in the file's order) is `value` */
    double value;
    long value_at;    /* out: the byte where that value starts */
} model_spec;

static void put_int(FILE *f, long long v)
{
    unsigned long long m = v < 0 ? 0 - (unsigned long long)v : (unsigned long long)v;
    unsigned char b[9];
    int n = 0;
    do {
        b[1 + n++] = (unsigned char)(m & 0xff);
        m >>= 8;
    } while (m);
    b[0] = (unsigned char)(n | (v < 0 ? 0x80 : 0));
    assert_int_equal(fwrite(b, 1, (size_t)n + 1, f), (size_t)n + 1);
}

/* The value x of field `field` (its `*count`-th): the spec's value where it asks. */
static void put_value(FILE *f, model_spec *m, int field, int *count, double x)
{
    int e;
    if (m->field == field && m->index == (*count)++) {
        x = m->value;
        m->value_at = ftell(f);
    }
    if (isnan(x)) {
        put_int(f, 0);
        put_int(f, 32002);
    } else if (isinf(x)) {
        put_int(f, 0);
        put_int(f, x > 0 ? 32000 : 32001);
    } else {
        double fr = frexp(x, &e); /* x = fr 2^e: 24 bits of mantissa, a float's */
        put_int(f, llround(ldexp(fr, 24)));
        put_int(f, e - 24);
    }
}

static void write_model(const char *path, model_spec *m)
{
    FILE *f = fopen(path, "wb");
    int c, t, l, k, n[5] = { 0, 0, 0, 0, 0 };
    assert_non_null(f);
    put_int(f, 1); /* version */
    put_int(f, -136);
    put_int(f, -1);
    for (k = 0; k < 136; k++)
        put_value(f, m, SPEC_MEAN, &n[SPEC_MEAN], m->mean[k]);
    put_int(f, m->ncasc);
    for (c = 0; c < m->ncasc; c++) {
        put_int(f, m->ntrees);
        for (t = 0; t < m->ntrees; t++) {
            put_int(f, 1); /* one split: feature pixels 0 and 1, the threshold */
            put_int(f, m->split[0]);
            put_int(f, m->split[1]);
            put_value(f, m, SPEC_THRESH, &n[SPEC_THRESH], m->thresh);
            put_int(f, m->nleaves);
            for (l = 0; l < m->nleaves; l++) {
                put_int(f, -136);
                put_int(f, -1);
                for (k = 0; k < 136; k++)
                    put_value(f, m, SPEC_LEAF, &n[SPEC_LEAF], m->leaf[k]);
            }
        }
    }
    put_int(f, m->ncasc); /* the anchors: points 1 and 2 */
    for (c = 0; c < m->ncasc; c++) {
        put_int(f, 2);
        put_int(f, m->anchor[0]);
        put_int(f, m->anchor[1]);
    }
    put_int(f, m->ncasc);
    for (c = 0; c < m->ncasc; c++) {
        put_int(f, 2);
        for (k = 0; k < 4; k++)
            put_value(f, m, SPEC_DELTA, &n[SPEC_DELTA], m->delta[k]);
    }
    assert_int_equal(fclose(f), 0);
}

/* A model of the layout above whose mean shape is an ellipse in the face box, its leaves
 * no step, its feature pixels a twentieth of the box from their points. */
static void plain_model(model_spec *m, int ncasc, int ntrees)
{
    int k;
    memset(m, 0, sizeof *m);
    for (k = 0; k < 68; k++) {
        m->mean[2 * k] = 0.5 + 0.3 * cos(2 * acos(-1) * k / 68);
        m->mean[2 * k + 1] = 0.5 + 0.35 * sin(2 * acos(-1) * k / 68);
    }
    m->delta[0] = m->delta[3] = 0.05;
    m->delta[1] = m->delta[2] = -0.05;
    m->ncasc = ncasc;
    m->ntrees = ntrees;
    m->field = SPEC_NONE;
    m->split[1] = m->anchor[1] = 1;
    m->nleaves = 2;
}

/* The model store holds the last model opened: the default again for the other tests. */
static void reopen_default_model(void)
{
    char err[600];
    tool_dlib *d;
    if (!have_file(tool_dlib_model_path()))
        return;
    assert_non_null(d = tool_dlib_open(NULL, err, sizeof err));
    tool_dlib_close(d);
}

/* A NaN, an infinity or a magnitude no model has in the mean shape, a split's threshold,
 * a leaf or a delta: refused with the file, the value's place and byte, and the value
 * named. The limits (10 face-box sides for the geometry, 65536 for a threshold, a
 * difference of pixel intensities) themselves are taken, and the plain model reads. */
static void dlib_wrapper_refuses_a_model_with_a_value_no_model_has(void **state)
{
    static const struct {
        int field, index;
        double value;
        const char *where, *shown;
    } bad[] = {
        { SPEC_MEAN, 3, NAN, "the mean shape's value 4 of 136 (point 2's y, at byte ", "is nan" },
        { SPEC_MEAN, 0, -INFINITY, "the mean shape's value 1 of 136 (point 1's x, at byte ", "is -inf" },
        { SPEC_MEAN, 135, 1e38, "the mean shape's value 136 of 136 (point 68's y, at byte ", "is 1e+38" },
        { SPEC_MEAN, 7, 10.5, "the mean shape's value 8 of 136 (point 4's y, at byte ", "is 10.5" },
        { SPEC_THRESH, 1, NAN, "cascade 2 of 2, tree 1 of 1, split 1 of 1: its threshold (at byte ", "is nan" },
        { SPEC_THRESH, 0, INFINITY, "cascade 1 of 2, tree 1 of 1, split 1 of 1: its threshold (at byte ", "is inf" },
        { SPEC_THRESH, 1, -1e38, "cascade 2 of 2, tree 1 of 1, split 1 of 1: its threshold (at byte ", "is -1e+38" },
        { SPEC_THRESH, 0, 70000, "cascade 1 of 2, tree 1 of 1, split 1 of 1: its threshold (at byte ", "is 70000" },
        { SPEC_LEAF, 140, NAN, "cascade 1 of 2, tree 1 of 1, leaf 2 of 2, value 5 of 136 (at byte ", "is nan" },
        { SPEC_LEAF, 272, INFINITY, "cascade 2 of 2, tree 1 of 1, leaf 1 of 2, value 1 of 136 (at byte ", "is inf" },
        { SPEC_LEAF, 9, 1e38, "cascade 1 of 2, tree 1 of 1, leaf 1 of 2, value 10 of 136 (at byte ", "is 1e+38" },
        { SPEC_LEAF, 9, -10.5, "cascade 1 of 2, tree 1 of 1, leaf 1 of 2, value 10 of 136 (at byte ", "is -10.5" },
        { SPEC_DELTA, 3, NAN, "cascade 1 of 2, feature pixel 2 of 2: its delta y (at byte ", "is nan" },
        { SPEC_DELTA, 4, -INFINITY, "cascade 2 of 2, feature pixel 1 of 2: its delta x (at byte ", "is -inf" },
        { SPEC_DELTA, 0, 1e38, "cascade 1 of 2, feature pixel 1 of 2: its delta x (at byte ", "is 1e+38" },
        { SPEC_DELTA, 6, 10.5, "cascade 2 of 2, feature pixel 2 of 2: its delta x (at byte ", "is 10.5" },
    };
    static const struct {
        int field;
        double value;
    } limit[] = { { SPEC_MEAN, -10 }, { SPEC_THRESH, 65536 }, { SPEC_LEAF, 10 }, { SPEC_DELTA, -10 } };
    char err[600], path[128], want[200];
    model_spec m;
    tool_dlib *d;
    size_t k;
    (void)state;
    if (!tool_detector_have_dlib()) {
        print_message("skip: this build has no dlib\n");
        skip();
    }
    /* a file of its own for each model: the store gives the model it holds for a path again */
    snprintf(path, sizeof path, "%s/values.dat", g_dir);
    plain_model(&m, 2, 1);
    write_model(path, &m);
    err[0] = 0;
    d = tool_dlib_open(path, err, sizeof err);
    if (!d)
        print_message("the plain model: %s\n", err);
    assert_non_null(d);
    tool_dlib_close(d);
    for (k = 0; k < sizeof limit / sizeof limit[0]; k++) {
        plain_model(&m, 2, 1);
        m.field = limit[k].field;
        m.index = 1;
        m.value = limit[k].value;
        snprintf(path, sizeof path, "%s/limit%d.dat", g_dir, (int)k);
        write_model(path, &m);
        assert_non_null(d = tool_dlib_open(path, err, sizeof err));
        tool_dlib_close(d);
        unlink(path);
    }
    for (k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        plain_model(&m, 2, 1);
        m.field = bad[k].field;
        m.index = bad[k].index;
        m.value = bad[k].value;
        m.value_at = -1;
        snprintf(path, sizeof path, "%s/bad%d.dat", g_dir, (int)k);
        write_model(path, &m);
        assert_true(m.value_at > 0);
        err[0] = 0;
        assert_null(tool_dlib_open(path, err, sizeof err));
        print_message("%s\n", err);
        assert_non_null(strstr(err, path));
        assert_non_null(strstr(err, "a dlib shape predictor model with a value no model has"));
        snprintf(want, sizeof want, "%s%ld) %s: ", bad[k].where, m.value_at, bad[k].shown);
        assert_non_null(strstr(err, want));
        unlink(path);
    }
    snprintf(path, sizeof path, "%s/values.dat", g_dir);
    unlink(path);
    reopen_default_model();
}

/* Indices that leave the arrays predict walks: a split's feature pixel beyond its cascade's
 * (two here), a feature pixel's point beyond the 68, a tree whose leaves are not its splits
 * plus one (three, four). dlib's own reader takes each (it checks none of them), so each
 * is refused with the wrapper's words, never read. */
static void dlib_wrapper_refuses_a_model_whose_indices_leave_its_arrays(void **state)
{
    static const struct {
        long split, anchor;
        int nleaves;
    } bad[] = { { 2, 1, 2 }, { 1, 68, 2 }, { 1, 1, 3 }, { 1, 1, 4 } };
    char err[600], path[128];
    model_spec m;
    size_t k;
    (void)state;
    if (!tool_detector_have_dlib()) {
        print_message("skip: this build has no dlib\n");
        skip();
    }
    for (k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        plain_model(&m, 2, 1);
        m.split[1] = bad[k].split;
        m.anchor[1] = bad[k].anchor;
        m.nleaves = bad[k].nleaves;
        snprintf(path, sizeof path, "%s/index%d.dat", g_dir, (int)k);
        write_model(path, &m);
        err[0] = 0;
        assert_null(tool_dlib_open(path, err, sizeof err));
        print_message("split pixel %ld, anchor %ld, %d leaves: %s\n", bad[k].split, bad[k].anchor, bad[k].nleaves,
                      err);
        assert_non_null(strstr(err, path));
        assert_non_null(strstr(err, "not a dlib shape predictor model"));
        unlink(path);
    }
    /* the same model with the indices in range reads */
    plain_model(&m, 2, 1);
    snprintf(path, sizeof path, "%s/index_ok.dat", g_dir);
    write_model(path, &m);
    {
        tool_dlib *d = tool_dlib_open(path, err, sizeof err);
        assert_non_null(d);
        tool_dlib_close(d);
    }
    unlink(path);
    reopen_default_model();
}

/* A model the reader takes whose shape runs away on a face: its points are never given,
 * -1 with the file and the reason, whichever guard of predict meets it first. */
static void dlib_wrapper_gives_no_points_where_a_models_shape_runs_away(void **state)
{
    enum { SIDE = 512 };
    static unsigned char grey[SIDE * SIDE];
    char err[600], path[128];
    model_spec m;
    tool_dlib *d;
    tool_dlib_face face;
    lmtruth t;
    fsp_scan *s;
    int k, c;
    (void)state;
    if (!have_dlib() || !have_file(ICT_HEAD) || plain_pass_only())
        skip();
    s = ict_head(&t, ICT_HEAD);
    assert_int_equal(front_picture(grey, SIDE, s), 0);
    free(s);
    for (c = 0; c < 5; c++) {
        const char *want = NULL;
        switch (c) {
        case 0: /* the plain model: the face and its points */
            plain_model(&m, 2, 1);
            break;
        case 1: /* eleven steps of 10 box sides right: 110 box sides after cascade 1 */
            plain_model(&m, 2, 11);
            for (k = 0; k < 68; k++)
                m.leaf[2 * k] = 10;
            want = "the shape ran away from the face box after cascade 1 (point 1: ";
            break;
        case 2: /* three such steps: 30 box sides right, within the shape's 100 but beyond
                 * the picture's width to its right (a box of 512 / 30 pixels or more) */
            plain_model(&m, 1, 3);
            for (k = 0; k < 68; k++)
                m.leaf[2 * k] = 10;
            want = "point 1 lies at (";
            break;
        case 3: /* a mean shape of points 1e-30 apart spread to a tenth of the box: the
                 * similarity from it scales by about 1e29 */
            plain_model(&m, 2, 1);
            for (k = 0; k < 136; k++) {
                m.mean[k] = k == 0 ? 1e-30 : 0;
                m.leaf[k] = 0.1 * cos(k);
            }
            want = "the shape's scale against the mean shape before cascade 2 is ";
            break;
        default: /* the ellipse a thirtieth of its size, spread to its size (a scale of
                  * 30, within the 1000) and feature pixels 10 box sides from their points:
                  * 300 box sides away */
            plain_model(&m, 2, 1);
            for (k = 0; k < 136; k++) {
                m.leaf[k] = (m.mean[k] - 0.5) * (1 - 1.0 / 30);
                m.mean[k] = 0.5 + (m.mean[k] - 0.5) / 30;
            }
            m.delta[0] = m.delta[1] = m.delta[2] = m.delta[3] = 10;
            want = "cascade 2's feature pixel 1 lies at (";
            break;
        }
        snprintf(path, sizeof path, "%s/runaway%d.dat", g_dir, c);
        write_model(path, &m);
        assert_non_null(d = tool_dlib_open(path, err, sizeof err));
        test_poison(&face, sizeof face);
        err[0] = 0;
        k = tool_dlib_find(d, grey, SIDE, SIDE, &face, err, sizeof err);
        print_message("case %d: %d %s\n", c, k, err);
        if (!want) {
            assert_int_equal(k, 1);
            for (k = 0; k < 68; k++)
                assert_true(isfinite(face.pts[k][0]) && isfinite(face.pts[k][1]));
        } else {
            assert_int_equal(k, -1);
            assert_non_null(strstr(err, path));
            assert_non_null(strstr(err, "the shape model's points for the face found are unusable: "));
            assert_non_null(strstr(err, want));
        }
        tool_dlib_close(d);
        unlink(path);
    }
    reopen_default_model();
}

/* --detector geometric is the core's detector, and says so. */
static void geometric_detector_is_the_cores(void **state)
{
    fsp_scan *s;
    fsp_landmarks truth;
    tool_detection d;
    tool_detect_opts o;
    fsp_synth_desc sd;
    (void)state;
    s = tool_scan_new(200, 200);
    assert_non_null(s);
    memset(&sd, 0, sizeof sd);
    assert_int_equal(fsp_synth_face(s, &truth, &sd), FSP_OK);
    memset(&o, 0, sizeof o);
    o.detector = TOOL_DETECTOR_GEOMETRIC;
    /* The synthetic face is in metres on a flatter cylinder than a head's rows: given its
     * unit, as test_landmark_detect does (without one every length is a fraction of a real
     * head's own size). */
    o.unit = 1;
    assert_int_equal(tool_detect(&d, s, &o, "synth"), 0);
    assert_int_equal(d.used, TOOL_DETECTOR_GEOMETRIC);
    assert_int_equal(d.has68, 0);
    assert_near(d.found.lm.row[FSP_RIGHT_EYE], truth.row[FSP_RIGHT_EYE], 2);
    assert_near(d.found.lm.col[FSP_LEFT_MOUTH], truth.col[FSP_LEFT_MOUTH], 2);
    free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(dlib_finds_the_shipped_ict_heads_points_within_the_targets),
        cmocka_unit_test(dlib_finds_random_identities_points_within_the_targets),
        cmocka_unit_test(dlib_finds_the_same_points_in_any_units),
        cmocka_unit_test(dlib_finds_a_turned_and_pitched_head),
        cmocka_unit_test(dlib_import_faces_the_frame_to_a_pitched_head),
        cmocka_unit_test(dlib_import_takes_the_axis_from_the_head_not_the_shoulders),
        cmocka_unit_test(dlib_follows_the_imports_guide_only_on_its_grid),
        cmocka_unit_test(dlib_final_points_are_the_median_of_the_views),
        cmocka_unit_test(dlib_mirrored_search_is_the_flipped_pictures_relabelled),
        cmocka_unit_test(dlib_wrappers_model_gives_dlibs_own_points),
        cmocka_unit_test(dlib_quick_gives_the_full_detections_direction_from_one_view_fewer),
        cmocka_unit_test(dlib_view_direction_ignores_two_points_carried_into_the_mouth),
        cmocka_unit_test(dlib_refines_only_the_features_named),
        cmocka_unit_test(dlib_finds_frans_points_with_and_without_colour),
        cmocka_unit_test(dlib_companions_on_a_second_thread_give_the_serial_points),
        cmocka_unit_test(dlib_keeps_the_points_of_eyes_modelled_as_holes_on_the_surface),
        cmocka_unit_test(dlib_refuses_non_faces),
        cmocka_unit_test(dlib_wrapper_names_a_missing_or_corrupt_model),
        cmocka_unit_test(dlib_wrapper_refuses_a_model_cut_short),
        cmocka_unit_test(dlib_wrapper_refuses_a_model_with_a_value_no_model_has),
        cmocka_unit_test(dlib_wrapper_refuses_a_model_whose_indices_leave_its_arrays),
        cmocka_unit_test(dlib_wrapper_gives_no_points_where_a_models_shape_runs_away),
        cmocka_unit_test(geometric_detector_is_the_cores),
    };
    int rc;
    if (!mkdtemp(g_dir))
        return 1;
    rc = cmocka_run_group_tests(tests, NULL, NULL);
    rmdir(g_dir);
    return rc;
}
