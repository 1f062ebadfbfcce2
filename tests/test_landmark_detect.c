/* tests/test_landmark_detect.c — automatic characteristic points (src/landmark_detect.c):
 * against truth from independent sources (the synthetic face's analytic points, the
 * ICT-FaceKit 68-point landmarks, Fran's hand-picked points), under changes that must not
 * move them (units, mirroring), and on bad input. Errors are the distance between the
 * detected and the true point on the scanned surface over the true eye distance
 * (tools/features/lmtruth.c, as bench/landmarkbench reports them). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "detect.h"
#include "files.h"
#include "lmtruth.h"
#include "testutil.h"

/* Grids of up to 512 x 512 samples, made in main. */
static fsp_scan *scan, *other;

/* The synthetic face is in metres, drawn with a human's proportions but not a human's
 * round head (its rows are a flatter cylinder): the tests of its points give the unit, as
 * `landmarks --unit 1` does; the head's own scale is tested on the ICT heads. */
static const fsp_landmarks_detect_desc metres = { 1.0, 0 };

typedef struct errors {
    double point[FSP_FEATURE_COUNT], mean, worst;
} errors;

/* Detects on s with desc; asserts success. */
static void detect(fsp_landmarks_found *found, const fsp_scan *s, const fsp_landmarks_detect_desc *desc)
{
    size_t size = fsp_landmarks_detect_work_size(s->rows, s->cols);
    void *work = malloc(size);
    fsp_diag d;
    assert_non_null(work);
    assert_ok(fsp_landmarks_detect(found, s, desc, work, size, &d), &d);
    free(work);
}

static void measure(errors *e, const fsp_scan *s, const fsp_landmarks *found, const fsp_landmarks *truth)
{
    double eye = lmtruth_eye_distance(s, truth);
    int f;
    assert_true(eye > 0);
    e->mean = e->worst = 0;
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        e->point[f] = lmtruth_point_distance(s, found->row[f], found->col[f], truth->row[f], truth->col[f]) / eye;
        e->mean += e->point[f] / FSP_FEATURE_COUNT;
        if (e->point[f] > e->worst)
            e->worst = e->point[f];
    }
}

static void synth_noisy(fsp_scan *s, fsp_landmarks *lm, int rows, int cols, double noise, double missing)
{
    fsp_synth_desc sd;
    memset(&sd, 0, sizeof sd);
    sd.rows = rows;
    sd.cols = cols;
    sd.seed = 9;
    sd.noise = noise;
    sd.missing = missing;
    assert_int_equal(fsp_synth_face(s, lm, &sd), FSP_OK);
}

static void synth(fsp_scan *s, fsp_landmarks *lm, int rows, int cols)
{
    synth_noisy(s, lm, rows, cols, 0, 0);
}

static void detect_finds_the_synthetic_faces_analytic_points(void **state)
{
    fsp_landmarks truth;
    fsp_landmarks_found found;
    errors e;
    (void)state;
    synth(scan, &truth, 200, 200);
    test_poison(&found, sizeof found);
    detect(&found, scan, &metres);
    measure(&e, scan, &found.lm, &truth);
    print_message("synthetic face: %.3f %.3f %.3f %.3f\n", e.point[0], e.point[1], e.point[2], e.point[3]);
    /* Bound: twice the worst measured, 0.017 (the code of 24 December 2026, before the
     * detector was made unit-free: re-measure when the detector changes). */
    assert_true(e.worst <= 0.035);
    /* The nose tip is the front of the nose: on the middle column, between eyes and mouth. */
    assert_near(found.nose_col, 99.5, 1.0);
    assert_true(found.nose_row > truth.row[FSP_RIGHT_EYE] && found.nose_row < truth.row[FSP_RIGHT_MOUTH]);
}

static void detect_fills_every_field_with_points_on_the_scan(void **state)
{
    fsp_landmarks truth;
    fsp_landmarks_found found;
    double p[3];
    int f, k;
    (void)state;
    synth(scan, &truth, 200, 200);
    test_poison(&found, sizeof found);
    detect(&found, scan, NULL);
    for (f = 0; f <= FSP_FEATURE_COUNT; f++) {
        double r = f < FSP_FEATURE_COUNT ? found.lm.row[f] : found.nose_row;
        double c = f < FSP_FEATURE_COUNT ? found.lm.col[f] : found.nose_col;
        assert_true(fsp_scan_point(scan, r, c, p));
        for (k = 0; k < 3; k++)
            assert_near(found.xyz[f][k], p[k], 1e-12);
        assert_true(found.confidence[f] >= 0 && found.confidence[f] <= 1);
    }
    /* The synthetic grid's rows are 0.26 m / 199 apart in height (synth.c); the median
     * step along the surface is at least that and, on a face, not much more. */
    assert_true(found.spacing[0] >= 0.26 / 199 * 0.999 && found.spacing[0] < 0.26 / 199 * 1.3);
    assert_true(found.spacing[1] > 0);
}

static void detect_finds_the_synthetic_points_through_noise_and_holes(void **state)
{
    fsp_landmarks truth;
    fsp_landmarks_found found;
    errors e;
    (void)state;
    synth_noisy(scan, &truth, 200, 200, 0.0003, 0.05); /* 0.3 mm noise, 5 % missing */
    detect(&found, scan, &metres);
    measure(&e, scan, &found.lm, &truth);
    print_message("noisy synthetic face: %.3f %.3f %.3f %.3f\n", e.point[0], e.point[1], e.point[2], e.point[3]);
    /* Bound: twice the worst measured, 0.024 (the code of 24 December 2026). */
    assert_true(e.worst <= 0.05);
}

static void detect_finds_the_synthetic_points_by_geometry_alone(void **state)
{
    fsp_landmarks truth;
    fsp_landmarks_found found;
    fsp_landmarks_detect_desc desc;
    errors e;
    (void)state;
    memset(&desc, 0, sizeof desc);
    desc.no_color = 1; /* the dark irises would give the eyes away */
    desc.unit = 1;
    synth(scan, &truth, 200, 200);
    detect(&found, scan, &desc);
    measure(&e, scan, &found.lm, &truth);
    print_message("synthetic face, geometry: %.3f %.3f %.3f %.3f\n", e.point[0], e.point[1], e.point[2], e.point[3]);
    /* The mouth corners are the lip line's ends. The eyes lie a human half lid opening out
     * of the inner corners (landmark_detect.c), and an inner corner is the sharpest crease
     * near the hollow beside the bridge: the synthetic face has a round socket centred on
     * each eye and no such crease, so the 5 mm minimum falls elsewhere in the socket:
     * 0.139 and 0.165 measured (0.012 and 0.063 from the 12 mm hollow alone; the real
     * faces need the crease, landmarkbench), the mouth corners 0.010 (the code of 24
     * December 2026, before the detector was made unit-free: re-measure when it changes).
     * Bounds: twice those. */
    assert_true(e.point[FSP_RIGHT_MOUTH] <= 0.02 && e.point[FSP_LEFT_MOUTH] <= 0.02);
    assert_true(e.point[FSP_RIGHT_EYE] <= 0.33 && e.point[FSP_LEFT_EYE] <= 0.33);
}

static void detect_finds_the_same_points_in_millimetres_as_in_metres(void **state)
{
    fsp_landmarks truth;
    fsp_landmarks_found m, mm, given;
    fsp_landmarks_detect_desc desc;
    int i, k, f;
    (void)state;
    synth(scan, &truth, 160, 180);
    assert_int_equal(fsp_scan_copy(other, scan), FSP_OK);
    for (i = 0; i < other->rows * other->cols; i++)
        for (k = 0; k < 3; k++)
            other->xyz[i][k] *= 1000.0;
    /* Without a unit every length is the head's own: the same points. */
    detect(&m, scan, NULL);
    detect(&mm, other, NULL);
    memset(&desc, 0, sizeof desc);
    desc.unit = 0.001;
    detect(&given, other, &desc);
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        assert_near(mm.lm.row[f], m.lm.row[f], 1e-6);
        assert_near(mm.lm.col[f], m.lm.col[f], 1e-6);
    }
    /* Given its unit, millimetres as metres. */
    detect(&m, scan, &metres);
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        assert_near(given.lm.row[f], m.lm.row[f], 1e-6);
        assert_near(given.lm.col[f], m.lm.col[f], 1e-6);
    }
    /* The spacing is in the scan's units. */
    assert_near(mm.spacing[0], 1000.0 * m.spacing[0], 1e-6);
}

static void detect_on_a_mirrored_face_finds_the_mirrored_points(void **state)
{
    fsp_landmarks truth;
    fsp_landmarks_found a, b;
    int r, c, f;
    (void)state;
    /* Noise and holes make the face asymmetric, so its mirror image is another face. */
    synth_noisy(scan, &truth, 200, 200, 0.0003, 0.02);
    assert_int_equal(fsp_scan_copy(other, scan), FSP_OK);
    /* Column c becomes cols - 1 - c and x changes sign: the same face, mirrored. */
    for (r = 0; r < scan->rows; r++)
        for (c = 0; c < scan->cols; c++) {
            int i = r * scan->cols + c, j = r * scan->cols + scan->cols - 1 - c;
            other->xyz[j][0] = -scan->xyz[i][0];
            other->xyz[j][1] = scan->xyz[i][1];
            other->xyz[j][2] = scan->xyz[i][2];
            other->valid[j] = scan->valid[i];
            memcpy(other->rgb[j], scan->rgb[i], sizeof scan->rgb[i]);
        }
    detect(&a, scan, NULL);
    detect(&b, other, NULL);
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        assert_near(b.lm.row[f ^ 1], a.lm.row[f], 0.05);
        assert_near(b.lm.col[f ^ 1], scan->cols - 1 - a.lm.col[f], 0.05);
    }
}

/* The six shared ICT heads imported as `facerender import --region REGION --rows R --cols C`
 * does it: every point within 0.08 eye distances of the 68-point truth, the mean within
 * 0.04, and each mouth corner found with confidence. The bounds are twice what was
 * measured over the three grids below (the worst point 0.042, identity002 on the whole
 * turn; the largest mean over the six heads of one grid 0.021; the code of 24 December
 * 2026, before the detector was made unit-free: re-measure when it changes); the targets,
 * 0.10 and 0.05, were 3 to 5 times the errors and let an eye 5 mm off pass. */
static void ict_heads_within_the_targets(tool_region region, int rows, int cols)
{
    static const char *const faces[] = { "generic_neutral_mesh", "identity000", "identity001",
                                         "identity002", "identity003", "identity004" };
    char mesh[1024], json[1024];
    const char *dir = test_shared_data();
    double sum = 0, worst = 0;
    int i, n = 0;
    if (!dir) {
        print_message("skip: no shared data (../shared/data or FSP_SHARED_DATA) for the ICT heads\n");
        skip();
    }
    if (getenv("FSP_SANITIZED")) {
        print_message("skipped: slow under the sanitizers\n");
        skip();
    }
    snprintf(json, sizeof json, "%s/ict/vertex_indices.json", dir);
    for (i = 0; i < 6; i++) {
        lmtruth t;
        fsp_landmarks_found found;
        errors e;
        FILE *f;
        tool_import_opts o;
        fsp_scan *s;
        snprintf(mesh, sizeof mesh, "%s/ict/%s.obj", dir, faces[i]);
        if (!(f = fopen(mesh, "rb"))) {
            print_message("skip: %s is absent\n", mesh);
            continue;
        }
        fclose(f);
        memset(&o, 0, sizeof o);
        o.region = region;
        o.rows = rows;
        o.cols = cols;
        s = lmtruth_ict(&t, mesh, json, &o);
        assert_non_null(s);
        detect(&found, s, NULL);
        measure(&e, s, &found.lm, &t.lm);
        free(s);
        print_message("%s: %.3f %.3f %.3f %.3f (mouth confidence %.2f %.2f)\n", faces[i], e.point[0], e.point[1],
                      e.point[2], e.point[3], found.confidence[FSP_RIGHT_MOUTH], found.confidence[FSP_LEFT_MOUTH]);
        assert_true(e.worst <= 0.08);
        assert_true(found.confidence[FSP_RIGHT_MOUTH] >= 0.5 && found.confidence[FSP_LEFT_MOUTH] >= 0.5);
        sum += e.mean;
        if (e.worst > worst)
            worst = e.worst;
        n++;
    }
    if (!n)
        skip();
    assert_true(sum / n <= 0.04);
}

static void detect_finds_the_ict_heads_68_point_landmarks_within_the_targets(void **state)
{
    (void)state;
    ict_heads_within_the_targets(TOOL_REGION_AUTO, 200, 200); /* as `facerender import` does it */
}

/* On the whole turn the crease under the nose of identity001, traced out along the
 * nasolabial folds, was taken for the lip line (its mouth corners 0.37 eye distances off). */
static void detect_finds_the_ict_heads_mouth_corners_on_the_whole_turn(void **state)
{
    (void)state;
    ict_heads_within_the_targets(TOOL_REGION_WHOLE, 200, 200);
}

/* At 300 x 300 (0.8 mm a sample) the lip line of identity002 broke off a few millimetres
 * from the middle (its mouth corners 0.36 off). */
static void detect_finds_the_ict_heads_mouth_corners_on_a_fine_face_window(void **state)
{
    (void)state;
    ict_heads_within_the_targets(TOOL_REGION_AUTO, 300, 300);
}

static void detect_finds_frans_hand_picked_points_within_the_targets(void **state)
{
    lmtruth t;
    fsp_landmarks_found found;
    errors e;
    fsp_scan *s;
    FILE *f = fopen("data/fran/fran_cut.vtk", "rb");
    (void)state;
    if (!f) /* the project's own data: its absence is a failure */
        fail_msg("no data/fran/fran_cut.vtk (run the tests from the top of the tree)");
    fclose(f);
    s = lmtruth_fran(&t, "data/fran");
    assert_non_null(s);
    assert_true(s->has_color);
    detect(&found, s, NULL);
    measure(&e, s, &found.lm, &t.lm);
    free(s);
    print_message("fran: %.3f %.3f %.3f %.3f\n", e.point[0], e.point[1], e.point[2], e.point[3]);
    /* Bounds: twice what was measured, the mean 0.047 and the worst 0.084 (the code of 24
     * December 2026, before the detector was made unit-free: re-measure when it changes). */
    assert_true(e.mean <= 0.10);
    assert_true(e.worst <= 0.17);
}

/* Fran through the head scanner as `facerender import` makes her grids (her mesh is
 * pre-cut: the whole turn is what exists of it), at 200 x 200 (0.8 x 1.0 mm) and 300 x 300:
 * her hand-picked points within the targets. (Her mouth corners were 0.10 and 0.12 off
 * before the mouth's scales came from the spacing at the mouth.) */
static void detect_finds_frans_points_on_the_head_scanners_grids(void **state)
{
    static const int sizes[] = { 200, 300 };
    FILE *f = fopen("data/fran/fran_cut.vtk", "rb");
    int i;
    (void)state;
    if (!f) /* the project's own data: its absence is a failure */
        fail_msg("no data/fran/fran_cut.vtk (run the tests from the top of the tree)");
    fclose(f);
    if (getenv("FSP_SANITIZED")) {
        print_message("skipped: slow under the sanitizers\n");
        skip();
    }
    for (i = 0; i < 2; i++) {
        lmtruth t;
        fsp_landmarks_found found;
        errors e;
        tool_import_opts o;
        fsp_scan *s;
        memset(&o, 0, sizeof o);
        o.region = TOOL_REGION_WHOLE;
        o.rows = o.cols = sizes[i];
        s = lmtruth_fran_scanned(&t, "data/fran", &o);
        assert_non_null(s);
        detect(&found, s, NULL);
        measure(&e, s, &found.lm, &t.lm);
        free(s);
        print_message("fran %d x %d: %.3f %.3f %.3f %.3f\n", sizes[i], sizes[i], e.point[0], e.point[1], e.point[2],
                      e.point[3]);
        /* Bounds: twice what was measured, the mean 0.040 and the worst 0.069 (300 x 300;
         * the code of 24 December 2026, before the detector was made unit-free). */
        assert_true(e.mean <= 0.08);
        assert_true(e.worst <= 0.14);
    }
}

/* The shipped ICT head (data/ict) with the model's own 68 landmark vertices
 * (ICT-FaceKit vertex_indices.json, idx_to_landmark_verts, written here so the test needs
 * no shared data), imported as `facerender import --region auto` does it. */
static const int ict_landmark_verts[68] = {
    1225, 1888, 1052, 367,  1719, 1722, 2199, 1447, 966,  3661, 4390, 3927, 3924, 2608,
    3272, 4088, 3443, 268,  493,  1914, 2044, 1401, 3615, 4240, 4114, 2734, 2509, 978,
    4527, 4942, 4857, 1140, 2075, 1147, 4269, 3360, 1507, 1542, 1537, 1528, 1518, 1511,
    3742, 3751, 3756, 3721, 3725, 3732, 5708, 5695, 2081, 0,    4275, 6200, 6213, 6346,
    6461, 5518, 5957, 5841, 5702, 5711, 5533, 6216, 6207, 6470, 5517, 5966
};

static fsp_scan *shipped_ict(lmtruth *t, const tool_import_opts *o)
{
    char dir[] = "/tmp/fsp_lmd_XXXXXX", json[256];
    FILE *f;
    fsp_scan *s;
    int k;
    assert_non_null(mkdtemp(dir));
    snprintf(json, sizeof json, "%s/v.json", dir);
    f = fopen(json, "w");
    assert_non_null(f);
    fprintf(f, "{\"idx_to_landmark_verts\": [");
    for (k = 0; k < 68; k++)
        fprintf(f, "%d%s", ict_landmark_verts[k], k < 67 ? ", " : "]}\n");
    fclose(f);
    s = lmtruth_ict(t, "data/ict/generic_neutral_mesh.obj.gz", json, o);
    remove(json);
    rmdir(dir);
    assert_non_null(s);
    return s;
}

static void refine_points(fsp_landmarks_found *found, const fsp_scan *s, const fsp_landmarks_seed *seed,
                          const fsp_landmarks_detect_desc *desc)
{
    size_t size = fsp_landmarks_detect_work_size(s->rows, s->cols);
    void *work = malloc(size);
    fsp_diag d;
    assert_non_null(work);
    assert_ok(fsp_landmarks_refine(found, s, seed, desc, work, size, &d), &d);
    free(work);
}

/* The five errors / true eye distance of (row, col) points p against the truth. */
static void errors5(double e[5], const fsp_scan *s, const fsp_real *rows, const fsp_real *cols, const lmtruth *t)
{
    double eye = lmtruth_eye_distance(s, &t->lm);
    int f;
    for (f = 0; f < 5; f++)
        e[f] = lmtruth_point_distance(s, rows[f], cols[f], f < 4 ? t->lm.row[f] : t->nose_row,
                                      f < 4 ? t->lm.col[f] : t->nose_col) / eye;
}

/* The five points found on ict-random HEAD, turned `yaw` degrees about the vertical
 * (lmtruth_write_transformed; 0: as it is), through `import --region auto` as fit MESH
 * takes it, each one's error against the model's own landmark vertices into e (eye
 * distances); 0, or -1 (said so) where the head is absent. */
static int random_head_errors(const char *dir, const char *head, double yaw, double e[5])
{
    char mesh[1024], json[1024], tmp[] = "/tmp/fsp_turned_XXXXXX", turned[64];
    lmtruth t;
    fsp_landmarks_found found;
    tool_import_opts o;
    fsp_scan *s;
    fsp_real rr[5], cc[5];
    FILE *f;
    int k;
    snprintf(json, sizeof json, "%s/ict/vertex_indices.json", dir);
    snprintf(mesh, sizeof mesh, "%s/ict-random/%s.obj.gz", dir, head);
    if (!(f = fopen(mesh, "rb"))) {
        print_message("skip: %s is absent\n", mesh);
        return -1;
    }
    fclose(f);
    memset(&o, 0, sizeof o);
    o.region = TOOL_REGION_AUTO;
    o.rows = o.cols = 200;
    if (yaw != 0) {
        fsp_mesh m;
        assert_int_equal(tool_load_mesh(&m, mesh), 0);
        assert_non_null(mkdtemp(tmp));
        snprintf(turned, sizeof turned, "%s/head.obj", tmp);
        assert_int_equal(lmtruth_write_transformed(turned, &m, 1, yaw, 0), 0);
        tool_free_mesh(&m);
        s = lmtruth_ict(&t, turned, json, &o);
        remove(turned);
        rmdir(tmp);
    } else
        s = lmtruth_ict(&t, mesh, json, &o);
    assert_non_null(s);
    detect(&found, s, NULL);
    for (k = 0; k < 5; k++) {
        rr[k] = k < 4 ? found.lm.row[k] : found.nose_row;
        cc[k] = k < 4 ? found.lm.col[k] : found.nose_col;
    }
    errors5(e, s, rr, cc, &t);
    free(s);
    return 0;
}

/* 1 where the random identities' tests cannot run (said so). */
static int random_heads_unavailable(const char *dir)
{
    if (!dir) {
        print_message("skip: no shared data (../shared/data or FSP_SHARED_DATA) for ict-random\n");
        return 1;
    }
    if (getenv("FSP_SANITIZED")) {
        print_message("skipped: slow under the sanitizers\n");
        return 1;
    }
    return 0;
}

/* Points k0 .. k1 - 1 of each head (turned by yaw[i] degrees) within bound of the
 * model's own landmark vertices, through random_head_errors; skipped without the data,
 * and skipped (not passed) when none of the heads' files is there. */
static void random_heads_within(const char *const *heads, const double *yaw, int n, int k0, int k1,
                                double bound)
{
    const char *dir = test_shared_data();
    char absent[256] = "";
    int i, k, ran = 0;
    if (random_heads_unavailable(dir))
        skip();
    for (i = 0; i < n; i++) {
        double e[5];
        if (random_head_errors(dir, heads[i], yaw[i], e) != 0) {
            size_t used = strlen(absent);
            snprintf(absent + used, sizeof absent - used, "%s%s", used ? ", " : "", heads[i]);
            continue;
        }
        ran++;
        print_message("%s turned %g: eyes %.3f %.3f, mouth %.3f %.3f, nose %.3f\n", heads[i], yaw[i], e[0],
                      e[1], e[2], e[3], e[4]);
        for (k = k0; k < k1; k++)
            assert_true(e[k] <= bound);
    }
    if (ran == 0) {
        print_message("skip: none of the %d heads ran (absent from %s/ict-random: %s)\n", n, dir, absent);
        skip();
    }
}

/* Two random ICT identities (ict-random train00 and train06: every identity mode drawn
 * at once) whose creases beside the nostrils are deeper than their inner eye corners:
 * taken as "eyes", they made the upper lip a face with a stronger score than the nose
 * (every point 0.5 to 1.0 eye distances off) while the nose's cap was the higher one at
 * 12 and at 20 mm. Through `import --region auto` as fit MESH takes them, against the
 * model's own landmark vertices; the ICT heads' bound (0.08) with the random identities'
 * margin: 0.10. */
static void detect_finds_the_nose_not_the_upper_lip_on_random_identities(void **state)
{
    static const char *const heads[] = { "train00", "train06" };
    static const double yaw[] = { 0, 0 };
    (void)state;
    random_heads_within(heads, yaw, 2, 0, 5, 0.10);
}

/* Two random ICT identities (ict-random train04 and train05) whose hollow beside the nasal
 * bridge lies 5 to 10 mm nearer the nose than the lid opening's inner corner: an eye put a
 * fixed distance out of that hollow was 0.12 to 0.19 eye distances off, inside the opening's
 * inner end. The eye centre is the middle of the lid opening itself (the lid margins at
 * 5 mm). Through `import --region auto` as fit MESH takes them, against the model's own
 * landmark vertices (the mean of its six lid contour points); measured 0.022 to 0.026,
 * allowed the ICT heads' bound, 0.08. */
static void detect_finds_the_eye_centre_in_the_lid_opening_on_random_identities(void **state)
{
    static const char *const heads[] = { "train04", "train05" };
    static const double yaw[] = { 0, 0 };
    (void)state;
    random_heads_within(heads, yaw, 2, FSP_RIGHT_EYE, FSP_LEFT_EYE + 1, 0.08);
}

/* A random ICT identity (ict-random train16) turned 20 degrees to its right: the head
 * frame turns it back, and on that grid the lip line fades to 0.6 to 0.85 mm, under the
 * 0.9 mm the trace needs, for 7 to 8 mm beside the middle (where the upper lip's
 * tubercle presses on the lower lip) and deepens to 3 mm towards the corner; a trace
 * that bridged no more than 6 mm of it put the left corner 0.35 eye distances short of
 * the truth. Turned either way, as it is unturned, every point lies within the random
 * identities' bound (0.10) of the model's own landmark vertices. */
static void detect_traces_the_lip_line_past_a_faded_stretch_on_a_turned_random_identity(void **state)
{
    static const char *const heads[] = { "train16", "train16" };
    static const double yaw[] = { -20, 20 };
    (void)state;
    random_heads_within(heads, yaw, 2, 0, 5, 0.10);
}

/* Seeds moved 0.08 eye distances from the truth in each of eight directions (every point
 * the same way, as a view detector's error is) come back to it: the refined points are
 * nearer the truth than the seeds. */
static void refine_recovers_the_shipped_ict_heads_points_from_perturbed_seeds(void **state)
{
    tool_import_opts o;
    lmtruth t;
    fsp_scan *s;
    double worst[5] = { 0, 0, 0, 0, 0 }, seed_worst = 0, iod_cols;
    int dir, f;
    (void)state;
    if (getenv("FSP_SANITIZED")) {
        print_message("skipped: slow under the sanitizers\n");
        skip();
    }
    memset(&o, 0, sizeof o);
    o.region = TOOL_REGION_AUTO;
    o.rows = o.cols = 200;
    s = shipped_ict(&t, &o);
    iod_cols = t.lm.col[FSP_LEFT_EYE] - t.lm.col[FSP_RIGHT_EYE];
    for (dir = 0; dir < 8; dir++) {
        fsp_landmarks_seed seed;
        fsp_landmarks_found found;
        double a = dir * 0.7853981633974483, e[5], es[5];
        fsp_real rr[5], cc[5];
        memset(&seed, 0, sizeof seed);
        for (f = 0; f < 5; f++) {
            seed.row[f] = (f < 4 ? t.lm.row[f] : t.nose_row) + 0.08 * iod_cols * sin(a);
            seed.col[f] = (f < 4 ? t.lm.col[f] : t.nose_col) + 0.08 * iod_cols * cos(a);
        }
        test_poison(&found, sizeof found);
        refine_points(&found, s, &seed, NULL);
        for (f = 0; f < 5; f++) {
            rr[f] = f < 4 ? found.lm.row[f] : found.nose_row;
            cc[f] = f < 4 ? found.lm.col[f] : found.nose_col;
        }
        errors5(e, s, rr, cc, &t);
        errors5(es, s, seed.row, seed.col, &t);
        print_message("direction %d: refined %.3f %.3f %.3f %.3f %.3f (seeds %.3f .. %.3f)\n", dir, e[0], e[1], e[2],
                      e[3], e[4], es[0], es[4]);
        /* No point ends further from the truth than its seed was. */
        for (f = 0; f < 5; f++)
            assert_true(e[f] <= es[f] + 1e-9 || e[f] <= 0.02);
        for (f = 0; f < 5; f++) {
            if (e[f] > worst[f])
                worst[f] = e[f];
            if (es[f] > seed_worst)
                seed_worst = es[f];
        }
    }
    free(s);
    print_message("worst refined: %.3f %.3f %.3f %.3f %.3f; worst seed %.3f\n", worst[0], worst[1], worst[2],
                  worst[3], worst[4], seed_worst);
    /* Measured: mouth corners 0.014 and 0.015, nose tip 0.036 (seeds up to 0.14): about
     * twice that. The eyes keep their seeds (the socket's centre lies beyond the radius on
     * this head), which the first check holds to. */
    assert_true(worst[FSP_RIGHT_MOUTH] <= 0.03 && worst[FSP_LEFT_MOUTH] <= 0.03);
    assert_true(worst[FSP_FEATURE_NOSE_TIP] <= 0.07);
}

/* The shipped ICT head (centimetres) scaled by 1e-6, 1 and 1e6 (micrometres of a head to
 * kilometres), and by 1e-12 (the scale that once crashed the detector; its lengths come
 * from the head now, so the overflow is reached only through a given unit:
 * detect_survives_a_unit_that_makes_lengths_wider_than_an_int): the same (row, col) points. The scales are powers of ten, not of two, so the
 * samples differ in their last bits, which moves a point only through the sub-sample
 * refinements: measured 6e-14 samples at most; allowed 1e-6. */
static void detect_finds_the_same_points_on_a_head_in_any_units(void **state)
{
    static const double scales[] = { 1e-6, 1e6, 1e-12, 1e12 };
    tool_import_opts o;
    lmtruth t;
    fsp_scan *s;
    fsp_landmarks_found ref, got;
    errors e;
    int i, k, f, j;
    (void)state;
    memset(&o, 0, sizeof o);
    o.region = TOOL_REGION_AUTO;
    o.rows = o.cols = 200;
    s = shipped_ict(&t, &o);
    detect(&ref, s, NULL);
    measure(&e, s, &ref.lm, &t.lm);
    print_message("shipped ICT head: %.3f %.3f %.3f %.3f\n", e.point[0], e.point[1], e.point[2], e.point[3]);
    /* Measured 0.043 worst (the eyes: the middle of the lid opening lies a sample or two
     * below and outward of the mean of the model's lid contour on this head): about one
     * and a half times that. */
    assert_true(e.worst <= 0.065);
    for (j = 0; j < 4; j++) {
        double most = 0;
        assert_int_equal(fsp_scan_copy(other, s), FSP_OK);
        for (i = 0; i < other->rows * other->cols; i++)
            for (k = 0; k < 3; k++)
                other->xyz[i][k] *= scales[j];
        detect(&got, other, NULL);
        for (f = 0; f < FSP_FEATURE_COUNT; f++) {
            most = fmax(most, fmax(fabs(got.lm.row[f] - ref.lm.row[f]), fabs(got.lm.col[f] - ref.lm.col[f])));
            assert_near(got.lm.row[f], ref.lm.row[f], 1e-6);
            assert_near(got.lm.col[f], ref.lm.col[f], 1e-6);
        }
        print_message("x %g: the points move by %g samples at most\n", scales[j], most);
        assert_near(got.nose_row, ref.nose_row, 1e-6);
        assert_near(got.nose_col, ref.nose_col, 1e-6);
    }
    free(s);
}

/* A bust in inches: the shipped head (centimetres) with a wide block below its chin
 * (shoulders 3.2 head widths across, as deep as the head, down to twice the head's height
 * below), all divided by 2.54, scanned by the head scanner's whole turn: the rows through
 * the shoulders are wider than the head's, the extent twice the head's, the unit none of
 * metres, centimetres or millimetres; the points are the head's. */
static void detect_finds_the_face_of_a_bust_with_shoulders(void **state)
{
    tool_import_opts o;
    fsp_mesh head, bust;
    fsp_scan *s;
    lmtruth t;
    fsp_landmarks_found found;
    errors e;
    char dir[] = "/tmp/fsp_bust_XXXXXX", path[256];
    double lo[3] = { 1e300, 1e300, 1e300 }, hi[3] = { -1e300, -1e300, -1e300 };
    int i, k;
    FILE *f;
    (void)state;
    if (getenv("FSP_SANITIZED")) {
        print_message("skipped: slow under the sanitizers\n");
        skip();
    }
    assert_int_equal(tool_load_mesh(&head, "data/ict/generic_neutral_mesh.obj.gz"), 0);
    for (i = 0; i < head.nvertices; i++)
        for (k = 0; k < 3; k++) {
            lo[k] = fmin(lo[k], head.positions[i][k]);
            hi[k] = fmax(hi[k], head.positions[i][k]);
        }
    assert_non_null(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/bust.obj", dir);
    f = fopen(path, "w");
    assert_non_null(f);
    for (i = 0; i < head.nvertices; i++)
        fprintf(f, "v %.9g %.9g %.9g\n", head.positions[i][0] / 2.54, head.positions[i][1] / 2.54,
                head.positions[i][2] / 2.54);
    {
        /* The block: x over 3.2 widths, y from the head's lowest point to twice its
         * height below, z over its depth (its 8 corners after the head's vertices). */
        double w = 1.6 * (hi[0] - lo[0]), cx = 0.5 * (lo[0] + hi[0]), y0 = lo[1] + 0.02 * (hi[1] - lo[1]);
        double y1 = lo[1] - 1.0 * (hi[1] - lo[1]);
        int c;
        static const int quads[6][4] = { { 0, 1, 3, 2 }, { 4, 6, 7, 5 }, { 0, 4, 5, 1 },
                                         { 2, 3, 7, 6 }, { 0, 2, 6, 4 }, { 1, 5, 7, 3 } };
        for (c = 0; c < 8; c++)
            fprintf(f, "v %.9g %.9g %.9g\n", (cx + (c & 1 ? w : -w)) / 2.54, (c & 2 ? y0 : y1) / 2.54,
                    (c & 4 ? hi[2] : lo[2]) / 2.54);
        for (i = 0; i < head.ntriangles; i++)
            fprintf(f, "f %d %d %d\n", head.triangles[i][0] + 1, head.triangles[i][1] + 1, head.triangles[i][2] + 1);
        for (c = 0; c < 6; c++)
            fprintf(f, "f %d %d %d %d\n", head.nvertices + quads[c][0] + 1, head.nvertices + quads[c][1] + 1,
                    head.nvertices + quads[c][2] + 1, head.nvertices + quads[c][3] + 1);
    }
    fclose(f);
    assert_int_equal(tool_load_mesh(&bust, path), 0);
    assert_int_equal(bust.nvertices, head.nvertices + 8);
    tool_free_mesh(&bust);
    tool_free_mesh(&head);
    memset(&o, 0, sizeof o);
    o.region = TOOL_REGION_WHOLE;
    o.rows = o.cols = 200;
    {
        /* The truth: the model's vertices, as for the head (lmtruth maps them in the
         * bust's grid). */
        char json[256];
        FILE *jf;
        snprintf(json, sizeof json, "%s/v.json", dir);
        jf = fopen(json, "w");
        assert_non_null(jf);
        fprintf(jf, "{\"idx_to_landmark_verts\": [");
        for (k = 0; k < 68; k++)
            fprintf(jf, "%d%s", ict_landmark_verts[k], k < 67 ? ", " : "]}\n");
        fclose(jf);
        s = lmtruth_ict(&t, path, json, &o);
        remove(json);
    }
    remove(path);
    rmdir(dir);
    assert_non_null(s);
    detect(&found, s, NULL);
    measure(&e, s, &found.lm, &t.lm);
    print_message("bust: %.3f %.3f %.3f %.3f\n", e.point[0], e.point[1], e.point[2], e.point[3]);
    /* Measured 0.052 worst: about twice that. */
    assert_true(e.worst <= 0.10);
    free(s);
}

static void detect_rejects_a_workspace_that_is_missing_small_or_unaligned(void **state)
{
    fsp_landmarks truth;
    fsp_landmarks_found found, before;
    size_t size;
    char *work;
    fsp_diag d;
    (void)state;
    synth(scan, &truth, 64, 64);
    size = fsp_landmarks_detect_work_size(64, 64);
    work = malloc(size + 8);
    assert_non_null(work);
    test_poison(&found, sizeof found);
    before = found;
    assert_result(fsp_landmarks_detect(&found, scan, NULL, NULL, size, &d), FSP_E_BUFFER, &d);
    assert_result(fsp_landmarks_detect(&found, scan, NULL, work, size - 1, &d), FSP_E_BUFFER, &d);
    assert_result(fsp_landmarks_detect(&found, scan, NULL, work + 1, size, &d), FSP_E_BUFFER, &d);
    assert_string_equal(d.field, "work");
    assert_memory_equal(&found, &before, sizeof found);
    free(work);
}

static void detect_work_size_grows_with_the_grid_and_is_zero_outside_the_limits(void **state)
{
    (void)state;
    assert_true(fsp_landmarks_detect_work_size(8, 8) > 0);
    assert_true(fsp_landmarks_detect_work_size(200, 200) == 625 * fsp_landmarks_detect_work_size(8, 8));
    assert_int_equal(fsp_landmarks_detect_work_size(0, 10), 0);
    assert_int_equal(fsp_landmarks_detect_work_size(10, 0), 0);
    assert_int_equal(fsp_landmarks_detect_work_size(FSP_SCAN_MAX_ROWS + 1, 10), 0);
    assert_int_equal(fsp_landmarks_detect_work_size(10, FSP_SCAN_MAX_COLS + 1), 0);
}

/* Runs the detector on `scan` and checks it fails with `want`, naming `field`, and leaves
 * the output alone. */
static void expect_failure(const fsp_scan *s, const fsp_landmarks_detect_desc *desc, fsp_result want,
                           const char *field)
{
    size_t size = fsp_landmarks_detect_work_size(s->rows, s->cols);
    void *work = malloc(size ? size : 8);
    fsp_landmarks_found found, before;
    fsp_diag d;
    assert_non_null(work);
    test_poison(&found, sizeof found);
    before = found;
    memset(&d, 0, sizeof d);
    assert_result(fsp_landmarks_detect(&found, s, desc, work, size ? size : 8, &d), want, &d);
    assert_string_equal(d.field, field);
    assert_true(d.message[0] != '\0');
    assert_memory_equal(&found, &before, sizeof found);
    free(work);
}

static void detect_rejects_grids_smaller_than_8_by_8(void **state)
{
    static const int sizes[][2] = { { 7, 200 }, { 200, 7 }, { 1, 1 }, { 7, 7 } };
    size_t k;
    int i;
    (void)state;
    for (k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
        assert_int_equal(fsp_scan_reset(scan, sizes[k][0], sizes[k][1]), FSP_OK);
        for (i = 0; i < scan->rows * scan->cols; i++) {
            scan->xyz[i][0] = i % scan->cols;
            scan->xyz[i][1] = -(i / scan->cols);
            scan->xyz[i][2] = 0;
            scan->valid[i] = 1;
        }
        expect_failure(scan, NULL, FSP_E_RANGE, "size");
    }
}

static void detect_rejects_an_all_missing_grid(void **state)
{
    (void)state;
    assert_int_equal(fsp_scan_reset(scan, 100, 100), FSP_OK);
    expect_failure(scan, NULL, FSP_E_DEGENERATE, "valid");
}

static void detect_rejects_a_flat_plane_as_no_face(void **state)
{
    int i;
    (void)state;
    assert_int_equal(fsp_scan_reset(scan, 120, 100), FSP_OK);
    for (i = 0; i < scan->rows * scan->cols; i++) { /* 2 mm samples, 24 x 20 cm */
        scan->xyz[i][0] = 0.002 * (i % scan->cols);
        scan->xyz[i][1] = -0.002 * (i / scan->cols);
        scan->xyz[i][2] = 0.1;
        scan->valid[i] = 1;
    }
    expect_failure(scan, NULL, FSP_E_DEGENERATE, "nose_tip");
}

static void detect_rejects_a_grid_whose_samples_all_coincide(void **state)
{
    int i;
    (void)state;
    assert_int_equal(fsp_scan_reset(scan, 50, 50), FSP_OK);
    for (i = 0; i < scan->rows * scan->cols; i++) {
        scan->xyz[i][0] = scan->xyz[i][1] = scan->xyz[i][2] = 0.05;
        scan->valid[i] = 1;
    }
    expect_failure(scan, NULL, FSP_E_DEGENERATE, "spacing");
}

static void detect_rejects_a_non_finite_valid_sample(void **state)
{
    fsp_landmarks truth;
    (void)state;
    synth(scan, &truth, 64, 64);
    scan->xyz[64 * 30 + 30][2] = NAN;
    scan->valid[64 * 30 + 30] = 1;
    expect_failure(scan, NULL, FSP_E_NOT_FINITE, "xyz");
}

static void detect_rejects_a_negative_or_non_finite_unit(void **state)
{
    static const double bad[] = { -1.0, -1e-9, NAN, INFINITY };
    fsp_landmarks truth;
    fsp_landmarks_detect_desc desc;
    size_t k;
    (void)state;
    synth(scan, &truth, 64, 64);
    memset(&desc, 0, sizeof desc);
    for (k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        desc.unit = bad[k];
        expect_failure(scan, &desc, FSP_E_RANGE, "unit");
    }
}

/* Samples spanning beyond 1e-100 .. 1e100 scan units (their squared lengths leave the
 * doubles' range) and a grid too coarse to hold an eye are clear errors, not a crash or
 * a wrong face. */
static void detect_rejects_units_and_spacing_out_of_range(void **state)
{
    static const double scale[] = { 1e-150, 1e150 };
    fsp_landmarks truth;
    int i, k, j;
    (void)state;
    for (j = 0; j < 2; j++) {
        synth(scan, &truth, 64, 64);
        for (i = 0; i < scan->rows * scan->cols; i++)
            for (k = 0; k < 3; k++)
                scan->xyz[i][k] *= scale[j];
        expect_failure(scan, NULL, FSP_E_RANGE, "xyz");
    }
    /* 10 x 10 samples over the synthetic head: some 25 mm apart, fewer than 3 between
     * the eyes at any size tried. */
    synth(scan, &truth, 10, 10);
    expect_failure(scan, NULL, FSP_E_RANGE, "spacing");
}

/* A given unit far from the grid's own: the synthetic head is in metres, told 1e-12 m a
 * scan unit its samples are 1.3e-15 m apart, so 4 mm is 3e12 samples, beyond an int (the
 * overflow that crashed the detector, now reached only through a unit given). Every
 * length is then wider than the grid and no cap has a face round it: a clear error and
 * the outputs untouched, not a crash. */
static void detect_survives_a_unit_that_makes_lengths_wider_than_an_int(void **state)
{
    fsp_landmarks truth;
    fsp_landmarks_detect_desc desc;
    (void)state;
    synth(scan, &truth, 64, 64);
    memset(&desc, 0, sizeof desc);
    desc.unit = 1e-12;
    expect_failure(scan, &desc, FSP_E_DEGENERATE, "nose_tip");
}

static void expect_refine_failure(const fsp_scan *s, const fsp_landmarks_seed *seed, fsp_result want,
                                  const char *field)
{
    size_t size = fsp_landmarks_detect_work_size(s->rows, s->cols);
    void *work = malloc(size);
    fsp_landmarks_found found, before;
    fsp_diag d;
    assert_non_null(work);
    test_poison(&found, sizeof found);
    before = found;
    memset(&d, 0, sizeof d);
    assert_result(fsp_landmarks_refine(&found, s, seed, NULL, work, size, &d), want, &d);
    if (field)
        assert_string_equal(d.field, field);
    assert_true(d.message[0] != '\0');
    assert_memory_equal(&found, &before, sizeof found);
    free(work);
}

/* Seeds outside the grid or not finite, a radius outside [0, 1], seeds not in a face's
 * order, and two eyes on one point are errors that leave the output alone. */
static void refine_rejects_bad_seeds(void **state)
{
    fsp_landmarks truth;
    fsp_landmarks_seed seed, bad;
    int f;
    (void)state;
    synth(scan, &truth, 120, 120);
    memset(&seed, 0, sizeof seed);
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        seed.row[f] = truth.row[f];
        seed.col[f] = truth.col[f];
    }
    seed.row[FSP_FEATURE_NOSE_TIP] = 0.5 * (truth.row[FSP_RIGHT_EYE] + truth.row[FSP_RIGHT_MOUTH]);
    seed.col[FSP_FEATURE_NOSE_TIP] = 59.5;
    bad = seed;
    bad.col[FSP_LEFT_EYE] = 120;
    expect_refine_failure(scan, &bad, FSP_E_RANGE, "left_eye");
    bad = seed;
    bad.row[FSP_FEATURE_NOSE_TIP] = NAN;
    expect_refine_failure(scan, &bad, FSP_E_RANGE, "nose_tip");
    bad = seed;
    bad.radius = 1.5;
    expect_refine_failure(scan, &bad, FSP_E_RANGE, "radius");
    bad = seed;
    bad.radius = -0.1;
    expect_refine_failure(scan, &bad, FSP_E_RANGE, "radius");
    bad = seed;
    bad.col[FSP_RIGHT_EYE] = seed.col[FSP_LEFT_EYE] + 1; /* the eyes swapped */
    expect_refine_failure(scan, &bad, FSP_E_LANDMARKS, NULL);
    {
        /* Good seeds pass (the bad ones above failed for their own reason). */
        fsp_landmarks_found found;
        refine_points(&found, scan, &seed, NULL);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(detect_finds_the_synthetic_faces_analytic_points),
        cmocka_unit_test(detect_fills_every_field_with_points_on_the_scan),
        cmocka_unit_test(detect_finds_the_synthetic_points_through_noise_and_holes),
        cmocka_unit_test(detect_finds_the_synthetic_points_by_geometry_alone),
        cmocka_unit_test(detect_finds_the_same_points_in_millimetres_as_in_metres),
        cmocka_unit_test(detect_on_a_mirrored_face_finds_the_mirrored_points),
        cmocka_unit_test(detect_finds_the_ict_heads_68_point_landmarks_within_the_targets),
        cmocka_unit_test(detect_finds_the_ict_heads_mouth_corners_on_the_whole_turn),
        cmocka_unit_test(detect_finds_the_ict_heads_mouth_corners_on_a_fine_face_window),
        cmocka_unit_test(detect_finds_frans_hand_picked_points_within_the_targets),
        cmocka_unit_test(detect_finds_frans_points_on_the_head_scanners_grids),
        cmocka_unit_test(detect_finds_the_nose_not_the_upper_lip_on_random_identities),
        cmocka_unit_test(detect_finds_the_eye_centre_in_the_lid_opening_on_random_identities),
        cmocka_unit_test(detect_traces_the_lip_line_past_a_faded_stretch_on_a_turned_random_identity),
        cmocka_unit_test(refine_recovers_the_shipped_ict_heads_points_from_perturbed_seeds),
        cmocka_unit_test(detect_finds_the_same_points_on_a_head_in_any_units),
        cmocka_unit_test(detect_finds_the_face_of_a_bust_with_shoulders),
        cmocka_unit_test(detect_rejects_a_workspace_that_is_missing_small_or_unaligned),
        cmocka_unit_test(detect_work_size_grows_with_the_grid_and_is_zero_outside_the_limits),
        cmocka_unit_test(detect_rejects_grids_smaller_than_8_by_8),
        cmocka_unit_test(detect_rejects_an_all_missing_grid),
        cmocka_unit_test(detect_rejects_a_flat_plane_as_no_face),
        cmocka_unit_test(detect_rejects_a_grid_whose_samples_all_coincide),
        cmocka_unit_test(detect_rejects_a_non_finite_valid_sample),
        cmocka_unit_test(detect_rejects_a_negative_or_non_finite_unit),
        cmocka_unit_test(detect_rejects_units_and_spacing_out_of_range),
        cmocka_unit_test(detect_survives_a_unit_that_makes_lengths_wider_than_an_int),
        cmocka_unit_test(refine_rejects_bad_seeds),
    };
    int rc;
    /* the geometric detector's own path: its coarse grid cuts the windows too */
    tool_detect_options.detector = TOOL_DETECTOR_GEOMETRIC;
    scan = tool_scan_new(FSP_SCAN_MAX_ROWS, FSP_SCAN_MAX_COLS);
    other = tool_scan_new(FSP_SCAN_MAX_ROWS, FSP_SCAN_MAX_COLS);
    if (!scan || !other)
        return 1;
    rc = cmocka_run_group_tests(tests, NULL, NULL);
    free(scan);
    free(other);
    return rc;
}
