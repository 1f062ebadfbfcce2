/* tests/test_import.c — the tools' mesh import (tools/features/import.c): gzipped meshes, the
 * shipped ICT head through the head scanner, and the no-hand-work fit on it. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <zlib.h>

#include "import.h"
#include "lmtruth.h"
#include "testutil.h"

#define ICT_HEAD "data/ict/generic_neutral_mesh.obj.gz"

/* The ICT-FaceKit model's own landmark vertices (vertex_indices.json,
 * idx_to_landmark_verts of the 68-point layout): the eye centre is the mean of points
 * 36-41 (right) and 42-47 (left), the mouth corners are points 48 and 54. */
static const int right_eye_v[6] = { 1507, 1542, 1537, 1528, 1518, 1511 };
static const int left_eye_v[6] = { 3742, 3751, 3756, 3721, 3725, 3732 };
static const int right_mouth_v = 5708, left_mouth_v = 6213;

static int write_gz(const char *path, const char *text)
{
    gzFile g = gzopen(path, "wb9");
    int ok;
    if (!g)
        return -1;
    ok = gzputs(g, text) == (int)strlen(text);
    return gzclose(g) == Z_OK && ok ? 0 : -1;
}

static void gzipped_obj_reads_as_the_plain_one(void **state)
{
    const char *obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvt 0 1\n"
                      "f 1/1 2/2 3/3\nf 1/1 3/3 4/2\n";
    char dir[] = "/tmp/fsp_import_XXXXXX", gz[256], plain[256];
    fsp_mesh a, b;
    FILE *f;
    int i;
    (void)state;
    assert_non_null(mkdtemp(dir));
    snprintf(gz, sizeof gz, "%s/m.obj.gz", dir);
    snprintf(plain, sizeof plain, "%s/m.obj", dir);
    assert_int_equal(write_gz(gz, obj), 0);
    f = fopen(plain, "wb");
    assert_non_null(f);
    fputs(obj, f);
    fclose(f);
    assert_true(tool_is_mesh_path(gz));
    assert_false(tool_is_mesh_path("m.fsg"));
    assert_false(tool_is_mesh_path("m.gz"));
    assert_int_equal(tool_load_mesh(&a, gz), 0);
    assert_int_equal(tool_load_mesh(&b, plain), 0);
    assert_int_equal(a.nvertices, 4);
    assert_int_equal(a.ntriangles, 2);
    assert_int_equal(a.nvertices, b.nvertices);
    assert_int_equal(a.ntriangles, b.ntriangles);
    assert_memory_equal(a.positions, b.positions, sizeof a.positions[0] * 4);
    assert_memory_equal(a.triangles, b.triangles, sizeof a.triangles[0] * 2);
    assert_memory_equal(a.texcoords, b.texcoords, sizeof a.texcoords[0] * 4);
    for (i = 0; i < 3; i++)
        assert_near(a.positions[3][i], i == 2 ? 1.0 : 0.0, 0.0);
    tool_free_mesh(&a);
    tool_free_mesh(&b);
    remove(gz);
    remove(plain);
    remove(dir);
}

static int have_ict_head(void)
{
    FILE *f = fopen(ICT_HEAD, "rb");
    if (!f)
        return 0;
    fclose(f);
    return 1;
}

static void shipped_ict_head_faces_forward_in_its_whole_scan(void **state)
{
    tool_import_opts o;
    tool_import_info info;
    fsp_scan *scan;
    (void)state;
    if (!have_ict_head()) {
        print_message("skip: no %s (run from the source tree)\n", ICT_HEAD);
        skip();
    }
    memset(&o, 0, sizeof o);
    o.region = TOOL_REGION_WHOLE;
    o.rows = 120;
    o.cols = 160;
    scan = tool_import(ICT_HEAD, &o, &info);
    assert_non_null(scan);
    assert_int_equal(scan->rows, 120);
    assert_int_equal(scan->cols, 160);
    /* The model looks along +z with y up (its documentation); its sagittal plane x = 0. */
    assert_true(info.frame.z[2] > cos(1.0 * 3.141592653589793 / 180));
    assert_true(info.frame.y[1] > cos(1.0 * 3.141592653589793 / 180));
    assert_near(info.frame.origin[0], 0.0, 0.05);
    /* The whole turn: most rays meet the head. */
    assert_true(fsp_scan_count_valid(scan) > 120 * 160 * 8 / 10);
    free(scan);
}

/* The distance between the true eyes. */
static fsp_real eye_distance(fsp_real truth[FSP_FEATURE_COUNT][3])
{
    fsp_real e = 0;
    int k;
    for (k = 0; k < 3; k++)
        e += (truth[FSP_LEFT_EYE][k] - truth[FSP_RIGHT_EYE][k]) *
             (truth[FSP_LEFT_EYE][k] - truth[FSP_RIGHT_EYE][k]);
    return sqrt(e);
}

/* Fits `scan` as `facerender fit MESH` does: pinned on lm, three rounds of correction. */
static void fit_as_fit_mesh_does(fsp_mask *mask, fsp_fit_report *rep, const fsp_scan *scan,
                                 const fsp_landmarks *lm)
{
    fsp_params params;
    fsp_fit_desc fd;
    fsp_diag d;
    const size_t psize = fsp_params_bytes(scan->rows, scan->cols), wsize = fsp_fit_workspace_size(scan);
    void *pmem = malloc(psize), *work = malloc(wsize);
    assert_non_null(pmem);
    assert_non_null(work);
    assert_ok(fsp_params_init(&params, scan->rows, scan->cols, pmem, psize), NULL);
    assert_ok(fsp_param_pinned(&params, scan, lm, &d), &d);
    fsp_mask_init(mask);
    fsp_mask_default_trims(mask);
    memset(&fd, 0, sizeof fd);
    fd.corrections = 3;
    assert_ok(fsp_fit_grid(mask, scan, &params, &fd, work, wsize, rep, &d), &d);
    free(work);
    free(pmem);
}

/* The mask at the features' Greville values within bound eye distances of the truth. */
static void features_within(const fsp_mask *mask, fsp_real truth[FSP_FEATURE_COUNT][3], fsp_real eye,
                            double bound, const char *who)
{
    int f, k;
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        int r, c;
        fsp_real pt[FSP_MASK_DIM], dd = 0;
        fsp_feature_cp((fsp_feature)f, &r, &c);
        fsp_mask_eval(mask, (fsp_real)(r - 1), (fsp_real)(c - 1), pt, NULL, NULL);
        for (k = 0; k < 3; k++)
            dd += (pt[k] - truth[f][k]) * (pt[k] - truth[f][k]);
        print_message("%s: %s: mask at its Greville values %.4f eye distances from the truth\n", who,
                      fsp_feature_name((fsp_feature)f), sqrt(dd) / eye);
        assert_true(sqrt(dd) <= bound * eye);
    }
}

static void ict_head_fits_with_no_hand_work_within_the_targets(void **state)
{
    /* The documented accuracy of `fit MESH` on an ICT head: rms_closest <= 0.02 eye distances,
     * the mask at the Greville values of (6,5), (9,5), (6,8), (9,8) within 0.10 eye
     * distances of the true points (the model's own landmarks, above). The model's eye
     * landmark (the mean of the lid contour) lies about 4 mm behind the cornea, so each true
     * point is taken to the scanned surface along the scanner's ray through it (as
     * landmarkbench's truth is) and the error is measured there. */
    tool_import_opts o;
    tool_import_info info;
    fsp_mesh mesh;
    fsp_scan *scan;
    fsp_landmarks lm;
    fsp_mask mask;
    fsp_fit_report rep;
    fsp_real truth[FSP_FEATURE_COUNT][3], eye;
    int f, k;
    (void)state;
    if (!have_ict_head()) {
        print_message("skip: no %s (run from the source tree)\n", ICT_HEAD);
        skip();
    }
    memset(&o, 0, sizeof o);
    scan = tool_import(ICT_HEAD, &o, &info);
    assert_non_null(scan);
    assert_int_equal(tool_detect_landmarks(&lm, scan, ICT_HEAD, NULL), 0); /* a miss fails, never skips */
    assert_int_equal(tool_load_mesh(&mesh, ICT_HEAD), 0);
    for (k = 0; k < 3; k++) {
        fsp_real re = 0, le = 0;
        int j;
        for (j = 0; j < 6; j++) {
            re += mesh.positions[right_eye_v[j]][k] / 6;
            le += mesh.positions[left_eye_v[j]][k] / 6;
        }
        truth[FSP_RIGHT_EYE][k] = re;
        truth[FSP_LEFT_EYE][k] = le;
        truth[FSP_RIGHT_MOUTH][k] = mesh.positions[right_mouth_v][k];
        truth[FSP_LEFT_MOUTH][k] = mesh.positions[left_mouth_v][k];
    }
    tool_free_mesh(&mesh);
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        fsp_real p[3];
        double row, col, on[3];
        lmtruth_frame_point(&info.frame, truth[f], p);
        fsp_scan_window_to_grid(&info.window, scan->rows, scan->cols, p[1], atan2(p[0], p[2]), &row, &col);
        assert_true(fsp_scan_point(scan, row, col, on)); /* the ray meets the scan there */
        for (k = 0; k < 3; k++)
            truth[f][k] = (fsp_real)on[k];
    }
    eye = eye_distance(truth);
    fit_as_fit_mesh_does(&mask, &rep, scan, &lm);
    print_message("ict: rms_closest %.4f eye distances (eye distance %.3f)\n",
                  rep.errors.rms_closest / eye, eye);
    assert_true(rep.errors.rms_closest <= 0.02 * eye);
    features_within(&mask, truth, eye, 0.10, "ict");
    free(scan);
}

static void fran_fits_with_no_hand_work_within_the_targets(void **state)
{
    /* The documented accuracy of `fit data/fran/fran_cut.vtk --texture ...` (the head scanner,
     * points found from colour and geometry, pinned, three correction rounds):
     * rms_closest <= 1.0 mm and the mask at the features' Greville values within 0.20 eye
     * distances of her hand-picked points (data/fran/fran.fsl, picked on the 49 x 45 grid
     * about her scanner's axis, whose samples lie on the mesh in its own coordinates). */
    tool_import_opts o;
    tool_import_info info;
    lmtruth t;
    fsp_scan *legacy, *scan;
    fsp_landmarks lm;
    fsp_mask mask;
    fsp_fit_report rep;
    fsp_real truth[FSP_FEATURE_COUNT][3], eye;
    int f, k;
    (void)state;
    legacy = lmtruth_fran(&t, "data/fran");
    if (!legacy) {
        print_message("skip: no data/fran (run from the source tree)\n");
        skip();
    }
    memset(&o, 0, sizeof o);
    o.texture = "data/fran/fran_cut.png";
    scan = tool_import("data/fran/fran_cut.vtk", &o, &info);
    assert_non_null(scan);
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        double on[3];
        fsp_real p[3];
        assert_true(fsp_scan_point(legacy, t.lm.row[f], t.lm.col[f], on));
        for (k = 0; k < 3; k++)
            p[k] = (fsp_real)on[k];
        lmtruth_frame_point(&info.frame, p, truth[f]);
    }
    free(legacy);
    eye = eye_distance(truth);
    assert_int_equal(tool_detect_landmarks(&lm, scan, "fran_cut.vtk", NULL), 0);
    fit_as_fit_mesh_does(&mask, &rep, scan, &lm);
    print_message("fran: rms_closest %.3f mm (eye distance %.1f mm)\n", rep.errors.rms_closest * 1000,
                  eye * 1000);
    assert_true(rep.errors.rms_closest <= 0.0010);
    features_within(&mask, truth, eye, 0.20, "fran");
    free(scan);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(gzipped_obj_reads_as_the_plain_one),
        cmocka_unit_test(shipped_ict_head_faces_forward_in_its_whole_scan),
        cmocka_unit_test(ict_head_fits_with_no_hand_work_within_the_targets),
        cmocka_unit_test(fran_fits_with_no_hand_work_within_the_targets),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
