/* tests/test_scanner.c — the virtual cylindrical scanner (src/scanner.c): analytic
 * cylinder and sphere, a mesh with a hole, heads facing any direction, windows, bad input. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "import.h"
#include "testutil.h"

#define PI 3.141592653589793

static fsp_scan scan;

/* ---- meshes built here ---- */

typedef struct built {
    fsp_mesh m;
    int nt, na; /* heights and angles of the lattice */
} built;

static void built_free(built *b)
{
    free(b->m.positions);
    free(b->m.triangles);
    memset(b, 0, sizeof *b);
}

/* A lattice of na angles x nt rows of points p(row, angle index), closed around (the last
 * angle joins the first), two triangles per cell; cells for which skip() is true are left
 * out. */
typedef void (*point_fn)(int row, int k, int na, int nt, fsp_real out[3]);
typedef int (*omit_fn)(int row, int k, int na, int nt);

static void build(built *b, int nt, int na, point_fn point, omit_fn omit)
{
    int r, k, t = 0;
    memset(b, 0, sizeof *b);
    b->nt = nt;
    b->na = na;
    b->m.positions = malloc(sizeof *b->m.positions * (size_t)(nt * na));
    b->m.triangles = malloc(sizeof *b->m.triangles * (size_t)(2 * (nt - 1) * na));
    assert_non_null(b->m.positions);
    assert_non_null(b->m.triangles);
    for (r = 0; r < nt; r++)
        for (k = 0; k < na; k++)
            point(r, k, na, nt, b->m.positions[r * na + k]);
    for (r = 0; r + 1 < nt; r++)
        for (k = 0; k < na; k++) {
            uint32_t a = (uint32_t)(r * na + k), bb = (uint32_t)(r * na + (k + 1) % na);
            uint32_t c = (uint32_t)((r + 1) * na + k), d = (uint32_t)((r + 1) * na + (k + 1) % na);
            if (omit && omit(r, k, na, nt))
                continue;
            b->m.triangles[t][0] = a;
            b->m.triangles[t][1] = c;
            b->m.triangles[t][2] = bb;
            t++;
            b->m.triangles[t][0] = bb;
            b->m.triangles[t][1] = c;
            b->m.triangles[t][2] = d;
            t++;
        }
    b->m.nvertices = b->m.max_vertices = nt * na;
    b->m.ntriangles = b->m.max_triangles = t;
}

/* The tube of radius 0.1 about the y axis, heights 0 .. 0.2. */
static void tube_point(int r, int k, int na, int nt, fsp_real p[3])
{
    fsp_real th = 2 * PI * k / na;
    p[0] = 0.1 * sin(th);
    p[1] = 0.2 * r / (nt - 1);
    p[2] = 0.1 * cos(th);
}

/* The unit-0.1 sphere about the origin: row r at polar angle pi r / (nt - 1). */
static void sphere_point(int r, int k, int na, int nt, fsp_real p[3])
{
    fsp_real th = 2 * PI * k / na, ph = PI * r / (nt - 1);
    p[0] = 0.1 * sin(ph) * sin(th);
    p[1] = 0.1 * cos(ph);
    p[2] = 0.1 * sin(ph) * cos(th);
}

/* The hole: the cells of rows 8..11 and angles 3..6 of the 21 x 64 tube, that is heights
 * 0.08 .. 0.12 and angles 3 .. 7 times 2 pi / 64. */
static int hole_cell(int r, int k, int na, int nt)
{
    (void)na;
    (void)nt;
    return r >= 8 && r <= 11 && k >= 3 && k <= 6;
}

static void identity_frame(fsp_head_frame *f)
{
    memset(f, 0, sizeof *f);
    f->x[0] = 1;
    f->y[1] = 1;
    f->z[2] = 1;
}

/* ---- sampling ---- */

static void scanner_samples_a_cylinder_at_its_radius_everywhere(void **state)
{
    built b;
    fsp_head_frame f;
    fsp_scan_window w;
    fsp_diag d;
    int rows = 30, cols = 90, g, h, valid = 0;
    (void)state;
    build(&b, 21, 64, tube_point, NULL);
    identity_frame(&f);
    assert_ok(fsp_scanner_full_window(&w, &b.m, &f, cols), NULL);
    assert_near(w.y_top, 0.2, 1e-15);
    assert_near(w.y_bottom, 0.0, 1e-15);
    assert_near(w.theta0, -PI, 1e-15);
    assert_near(w.theta1, PI - 2 * PI / cols, 1e-15);
    assert_ok(fsp_scanner_scan(&scan, NULL, &b.m, &f, &w, rows, cols, &d), &d);
    assert_int_equal(scan.rows, rows);
    assert_int_equal(scan.cols, cols);
    for (g = 0; g < rows; g++)
        for (h = 0; h < cols; h++) {
            const fsp_real *p = scan.xyz[g * cols + h];
            if (!scan.valid[g * cols + h])
                continue;
            valid++;
            /* Every vertex is at radius 0.1, and the radius is interpolated linearly. */
            assert_near(sqrt(p[0] * p[0] + p[2] * p[2]), 0.1, 1e-12);
            assert_near(p[1], 0.2 - 0.2 * g / (rows - 1), 1e-12);
            assert_near(atan2(p[0], p[2]), -PI + 2 * PI * h / cols, h == 0 ? 2 * PI : 1e-12);
        }
    /* Only the seam behind the head (triangles across theta = pi are skipped) may miss. */
    assert_true(valid >= rows * (cols - 2));
    built_free(&b);
}

static void scanner_samples_a_sphere_within_its_interpolation_bound(void **state)
{
    /* The radius from the axis, sqrt(R² - y²), is interpolated linearly between the
     * vertices' heights: from below (it is concave), by at most h² / 8 max|ρ''| with
     * h = R pi / 48 the polar step and ρ'' = -R² / ρ³, ρ >= sqrt(R² - 0.09²). */
    built b;
    fsp_head_frame f;
    fsp_scan_window w = { 0.09, -0.09, -2.5, 2.5 };
    fsp_diag d;
    const fsp_real R = 0.1, h = R * PI / 48, rho = sqrt(R * R - 0.09 * 0.09);
    const fsp_real bound = h * h / 8 * R * R / (rho * rho * rho);
    int i, rows = 40, cols = 60, valid = 0;
    (void)state;
    build(&b, 49, 96, sphere_point, NULL);
    identity_frame(&f);
    assert_ok(fsp_scanner_scan(&scan, NULL, &b.m, &f, &w, rows, cols, &d), &d);
    for (i = 0; i < rows * cols; i++) {
        const fsp_real *p = scan.xyz[i];
        fsp_real r = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        assert_true(scan.valid[i]);
        valid++;
        assert_true(r <= R + 1e-12);
        assert_near(r, R, bound);
    }
    assert_int_equal(valid, rows * cols);
    assert_true(bound < 1e-3);
    built_free(&b);
}

static void scanner_leaves_the_samples_of_a_hole_invalid(void **state)
{
    built b;
    fsp_head_frame f;
    fsp_scan_window w = { 0.2, 0.0, -1.0, 1.0 };
    int rows = 41, cols = 81, g, hh, inside = 0;
    (void)state;
    build(&b, 21, 64, tube_point, hole_cell);
    identity_frame(&f);
    assert_ok(fsp_scanner_scan(&scan, NULL, &b.m, &f, &w, rows, cols, NULL), NULL);
    for (g = 0; g < rows; g++)
        for (hh = 0; hh < cols; hh++) {
            fsp_real y = 0.2 - 0.2 * g / (rows - 1), th = -1.0 + 2.0 * hh / (cols - 1);
            const fsp_real t0 = 3 * 2 * PI / 64, t1 = 7 * 2 * PI / 64, e = 1e-6;
            int in = th > t0 + e && th < t1 - e && y > 0.08 + e && y < 0.12 - e;
            int out = th < t0 - e || th > t1 + e || y < 0.08 - e || y > 0.12 + e;
            if (in) {
                assert_int_equal(scan.valid[g * cols + hh], 0);
                inside++;
            } else if (out) {
                assert_int_equal(scan.valid[g * cols + hh], 1);
            }
        }
    assert_true(inside > 20);
    built_free(&b);
}

static void scanner_keeps_the_outermost_surface(void **state)
{
    /* Two nested tubes: the scan sees the outer one only. */
    built a, b;
    fsp_mesh m;
    fsp_head_frame f;
    fsp_scan_window w = { 0.18, 0.02, -2.0, 2.0 };
    int i, k;
    (void)state;
    build(&a, 11, 48, tube_point, NULL);
    build(&b, 11, 48, tube_point, NULL);
    m = a.m;
    m.positions = malloc(sizeof *m.positions * (size_t)(2 * a.m.nvertices));
    m.triangles = malloc(sizeof *m.triangles * (size_t)(2 * a.m.ntriangles));
    assert_non_null(m.positions);
    assert_non_null(m.triangles);
    for (i = 0; i < a.m.nvertices; i++)
        for (k = 0; k < 3; k++) {
            m.positions[i][k] = a.m.positions[i][k];
            m.positions[a.m.nvertices + i][k] = b.m.positions[i][k] * (k == 1 ? 1.0 : 0.5);
        }
    for (i = 0; i < a.m.ntriangles; i++)
        for (k = 0; k < 3; k++) {
            m.triangles[a.m.ntriangles + i][k] = b.m.triangles[i][k] + (uint32_t)a.m.nvertices;
            m.triangles[i][k] = a.m.triangles[i][k];
        }
    m.nvertices = m.max_vertices = 2 * a.m.nvertices;
    m.ntriangles = m.max_triangles = 2 * a.m.ntriangles;
    identity_frame(&f);
    assert_ok(fsp_scanner_scan(&scan, NULL, &m, &f, &w, 20, 30, NULL), NULL);
    for (i = 0; i < 20 * 30; i++) {
        assert_true(scan.valid[i]);
        assert_near(sqrt(scan.xyz[i][0] * scan.xyz[i][0] + scan.xyz[i][2] * scan.xyz[i][2]), 0.1, 1e-12);
    }
    free(m.positions);
    free(m.triangles);
    built_free(&a);
    built_free(&b);
}

/* The work limit: K copies of one triangle that covers the whole window test K samples
 * per sample, and the limit is FSP_SCANNER_MAX_OVERDRAW per sample plus 4 per triangle:
 * 64 copies are scanned (to what one copy gives), 65 are refused at once. */
static void scanner_refuses_more_overlap_than_its_work_limit(void **state)
{
    fsp_real pos[3][3] = { { -10, -10, 1 }, { 10, -10, 1 }, { 0, 10, 1 } };
    uint32_t (*tri)[3] = malloc(sizeof *tri * 65);
    fsp_scan_window w = { 0.5, -0.5, -0.5, 0.5 };
    static fsp_real one[20 * 30][3];
    fsp_head_frame f;
    fsp_mesh m;
    fsp_diag d;
    int i, k, rows = 20, cols = 30;
    (void)state;
    assert_non_null(tri);
    for (i = 0; i < 65; i++)
        for (k = 0; k < 3; k++)
            tri[i][k] = (uint32_t)k;
    memset(&m, 0, sizeof m);
    m.positions = pos;
    m.triangles = tri;
    m.nvertices = m.max_vertices = 3;
    m.ntriangles = m.max_triangles = FSP_SCANNER_MAX_OVERDRAW;
    identity_frame(&f);
    m.ntriangles = m.max_triangles = 1;
    assert_ok(fsp_scanner_scan(&scan, NULL, &m, &f, &w, rows, cols, &d), &d);
    assert_int_equal(fsp_scan_count_valid(&scan), rows * cols);
    for (i = 0; i < rows * cols; i++)
        memcpy(one[i], scan.xyz[i], sizeof one[i]);
    m.ntriangles = m.max_triangles = FSP_SCANNER_MAX_OVERDRAW;
    assert_ok(fsp_scanner_scan(&scan, NULL, &m, &f, &w, rows, cols, &d), &d);
    assert_int_equal(fsp_scan_count_valid(&scan), rows * cols);
    for (i = 0; i < rows * cols; i++)
        for (k = 0; k < 3; k++)
            assert_near(scan.xyz[i][k], one[i][k], 0.0);
    m.ntriangles = m.max_triangles = FSP_SCANNER_MAX_OVERDRAW + 1;
    memset(&d, 0, sizeof d);
    assert_result(fsp_scanner_scan(&scan, NULL, &m, &f, &w, rows, cols, &d), FSP_E_TOO_LARGE, &d);
    assert_string_equal(d.field, "triangles");
    assert_int_equal(d.index, FSP_SCANNER_MAX_OVERDRAW);
    assert_int_equal(fsp_scan_count_valid(&scan), 0);
    free(tri);
}

/* ---- the head frame ---- */

/* A head-like closed-around surface: an egg-shaped section (half-width 0.075 across x,
 * half-depth 0.095 along z, wider at the back) with a nose bump at theta = 0, turned by
 * `yaw` about y and leant by `roll` about z. Only x = 0 is a mirror plane of it. */
static fsp_real g_yaw, g_roll;

static void head_point(int r, int k, int na, int nt, fsp_real p[3])
{
    fsp_real th = 2 * PI * k / na - PI, y = -0.12 + 0.24 * r / (nt - 1);
    fsp_real a = 0.075, b = 0.095, s = sin(th), c = cos(th);
    fsp_real rad = a * b / sqrt(b * b * s * s + a * a * c * c);
    fsp_real x, z, x1, y1;
    rad -= 0.012 * c;
    rad += 0.025 * exp(-th * th / (2 * 0.12 * 0.12) - (y + 0.01) * (y + 0.01) / (2 * 0.02 * 0.02));
    x = rad * s;
    z = rad * c;
    /* roll about z, then yaw about y */
    x1 = x * cos(g_roll) - y * sin(g_roll);
    y1 = x * sin(g_roll) + y * cos(g_roll);
    p[0] = x1 * cos(g_yaw) + z * sin(g_yaw);
    p[1] = y1;
    p[2] = -x1 * sin(g_yaw) + z * cos(g_yaw);
}

static fsp_real angle_between(const fsp_real a[3], const fsp_real b[3])
{
    fsp_real d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    fsp_real na = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    fsp_real nb = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    d /= na * nb;
    return acos(d > 1 ? 1 : d < -1 ? -1 : d);
}

static void check_frame(const fsp_head_frame *f, fsp_real yaw, fsp_real roll, fsp_real tol)
{
    fsp_real front[3], up[3], x[3];
    /* up = yaw(roll(0, 1, 0)), front = yaw(0, 0, 1) */
    up[0] = -sin(roll) * cos(yaw);
    up[1] = cos(roll);
    up[2] = sin(roll) * sin(yaw);
    front[0] = sin(yaw);
    front[1] = 0;
    front[2] = cos(yaw);
    if (angle_between(f->z, front) > tol || angle_between(f->y, up) > tol)
        print_error("yaw %g roll %g: front (%g %g %g) up (%g %g %g)\n", yaw, roll, f->z[0],
                    f->z[1], f->z[2], f->y[0], f->y[1], f->y[2]);
    assert_true(angle_between(f->z, front) <= tol);
    assert_true(angle_between(f->y, up) <= tol);
    /* right-handed and orthonormal: x = y × z */
    x[0] = f->y[1] * f->z[2] - f->y[2] * f->z[1];
    x[1] = f->y[2] * f->z[0] - f->y[0] * f->z[2];
    x[2] = f->y[0] * f->z[1] - f->y[1] * f->z[0];
    assert_true(angle_between(f->x, x) < 1e-9);
    assert_near(f->y[0] * f->z[0] + f->y[1] * f->z[1] + f->y[2] * f->z[2], 0.0, 1e-9);
}

static void *g_work;
static size_t g_work_size;

/* Builds the head of POINT (RINGS rings) turned by each of YAWS and checks that the frame
 * found faces it to within a degree. */
static void check_frames_at_yaws(const fsp_real *yaws, size_t n, int rings,
                                 void (*point)(int, int, int, int, fsp_real[3]))
{
    size_t i;
    fsp_diag d;
    for (i = 0; i < n; i++) {
        built b;
        fsp_head_frame f;
        g_yaw = yaws[i];
        g_roll = 0;
        build(&b, rings, 181, point, NULL);
        assert_ok(fsp_head_frame_find(&f, &b.m, NULL, g_work, g_work_size, &d), &d);
        check_frame(&f, g_yaw, 0, 1.0 * PI / 180);
        built_free(&b);
    }
}

static void head_frame_finds_a_head_facing_any_direction(void **state)
{
    const fsp_real yaws[] = { 0.0, 0.6, 2.8, -2.0 };
    (void)state;
    check_frames_at_yaws(yaws, sizeof yaws / sizeof yaws[0], 49, head_point);
}

/* The head above with a sliver behind it: two rings of vertices at the back (rows of a
 * finer mesh, 2.5 mm apart) stand 12 cm out over a few degrees, far beyond the nose's
 * 2.5 cm, as a stray piece of a mesh behind a head can (a random ICT identity had one, 5
 * cm out in one row of the search's grid). The nose spans many rows of that grid, the
 * sliver one or two: the frame faces the nose. (Turned by 2 radians the old maximum over
 * the rows faced the sliver.) */
static void head_with_sliver_point(int r, int k, int na, int nt, fsp_real p[3])
{
    fsp_real th = 2 * PI * k / na - PI, back = fabs(fabs(th) - PI);
    head_point(r, k, na, nt, p);
    if ((r == nt / 2 + 3 || r == nt / 2 + 4) && back < 0.04) {
        fsp_real len = sqrt(p[0] * p[0] + p[2] * p[2]);
        p[0] *= (len + 0.12) / len;
        p[2] *= (len + 0.12) / len;
    }
}

static void head_frame_faces_the_nose_not_a_sliver_behind_the_head(void **state)
{
    const fsp_real yaws[] = { 0.0, 2.0 };
    (void)state;
    check_frames_at_yaws(yaws, sizeof yaws / sizeof yaws[0], 97, head_with_sliver_point);
}

static void head_frame_undoes_a_sideways_lean(void **state)
{
    const fsp_real rolls[] = { 0.14, -0.1 };
    size_t i;
    fsp_diag d;
    (void)state;
    for (i = 0; i < 2; i++) {
        built b;
        fsp_head_frame f;
        g_yaw = 1.0;
        g_roll = rolls[i];
        build(&b, 49, 181, head_point, NULL);
        assert_ok(fsp_head_frame_find(&f, &b.m, NULL, g_work, g_work_size, &d), &d);
        check_frame(&f, g_yaw, g_roll, 1.0 * PI / 180);
        built_free(&b);
    }
}

static void rotate_mesh(fsp_mesh *m, const fsp_real (*orig)[3], fsp_real yaw, fsp_real roll)
{
    int i;
    for (i = 0; i < m->nvertices; i++) {
        fsp_real x = orig[i][0], y = orig[i][1], z = orig[i][2];
        fsp_real x1 = x * cos(roll) - y * sin(roll), y1 = x * sin(roll) + y * cos(roll);
        m->positions[i][0] = x1 * cos(yaw) + z * sin(yaw);
        m->positions[i][1] = y1;
        m->positions[i][2] = -x1 * sin(yaw) + z * cos(yaw);
    }
}

static void head_frame_finds_the_ict_head_turned_and_leant(void **state)
{
    const fsp_real cases[][2] = { { 0, 0 }, { 1.2, 0 }, { -2.5, 0 }, { 0.5, 0.12 } };
    char path[4096];
    fsp_mesh m;
    fsp_real (*orig)[3];
    size_t i;
    fsp_diag d;
    (void)state;
    if (!test_shared_data())
        skip();
    snprintf(path, sizeof path, "%s/ict/generic_neutral_mesh.obj", test_shared_data());
    {
        char *probe = test_read_file(path, &i);
        if (!probe) {
            print_message("skip: no %s\n", path);
            skip();
        }
        free(probe);
    }
    assert_int_equal(tool_load_mesh(&m, path), 0);
    orig = malloc(sizeof *orig * (size_t)m.nvertices);
    assert_non_null(orig);
    memcpy(orig, m.positions, sizeof *orig * (size_t)m.nvertices);
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        fsp_head_frame f;
        rotate_mesh(&m, (const fsp_real(*)[3])orig, cases[i][0], cases[i][1]);
        assert_ok(fsp_head_frame_find(&f, &m, NULL, g_work, g_work_size, &d), &d);
        /* The ICT model looks along +z with y up; its sagittal plane is x = 0. */
        check_frame(&f, cases[i][0], cases[i][1], 1.5 * PI / 180);
        assert_true(fabs(f.origin[0] * f.x[0] + f.origin[1] * f.x[1] + f.origin[2] * f.x[2]) < 0.5);
    }
    free(orig);
    tool_free_mesh(&m);
}

static void head_frame_rejects_bad_input_and_leaves_the_frame(void **state)
{
    built b;
    fsp_head_frame f, before;
    fsp_head_desc desc;
    fsp_mesh empty;
    fsp_diag d;
    (void)state;
    g_yaw = 0;
    g_roll = 0;
    build(&b, 9, 36, head_point, NULL);
    test_poison(&f, sizeof f);
    before = f;
    assert_result(fsp_head_frame_find(&f, &b.m, NULL, NULL, g_work_size, &d), FSP_E_BUFFER, &d);
    assert_result(fsp_head_frame_find(&f, &b.m, NULL, g_work, fsp_head_frame_work_size(NULL) - 1, &d),
                  FSP_E_BUFFER, &d);
    memset(&desc, 0, sizeof desc);
    desc.rows = 8;
    assert_result(fsp_head_frame_find(&f, &b.m, &desc, g_work, g_work_size, &d), FSP_E_RANGE, &d);
    assert_int_equal(fsp_head_frame_work_size(&desc), 0);
    desc.rows = FSP_SCAN_MAX_ROWS + 1;
    assert_int_equal(fsp_head_frame_work_size(&desc), 0);
    assert_result(fsp_head_frame_find(&f, &b.m, &desc, g_work, g_work_size, &d), FSP_E_RANGE, &d);
    desc.rows = 0;
    desc.max_roll = -0.1;
    assert_result(fsp_head_frame_find(&f, &b.m, &desc, g_work, g_work_size, &d), FSP_E_RANGE, &d);
    desc.max_roll = 0;
    desc.up[1] = NAN;
    assert_result(fsp_head_frame_find(&f, &b.m, &desc, g_work, g_work_size, &d), FSP_E_RANGE, &d);
    empty = b.m;
    empty.ntriangles = 0;
    assert_result(fsp_head_frame_find(&f, &empty, NULL, g_work, g_work_size, &d), FSP_E_DEGENERATE, &d);
    /* A coordinate whose square overflows, in x, y and z in turn: refused, naming the vertex. */
    {
        int j;
        for (j = 0; j < 3; j++) {
            fsp_real keep = b.m.positions[3][j];
            b.m.positions[3][j] = j == 1 ? -1e200 : j == 2 ? NAN : 1e200;
            assert_result(fsp_head_frame_find(&f, &b.m, NULL, g_work, g_work_size, &d), FSP_E_NOT_FINITE, &d);
            assert_string_equal(d.field, "vertex");
            assert_non_null(strstr(d.message, "vertex 4:"));
            b.m.positions[3][j] = keep;
        }
    }
    /* All vertices on one vertical line: no circle, no axis. */
    {
        int i;
        for (i = 0; i < b.m.nvertices; i++)
            b.m.positions[i][0] = b.m.positions[i][2] = 0.0;
    }
    assert_result(fsp_head_frame_find(&f, &b.m, NULL, g_work, g_work_size, &d), FSP_E_DEGENERATE, &d);
    assert_memory_equal(&f, &before, sizeof f);
    built_free(&b);
}

/* A bust: rows 0..5 a torso, an elliptic tube 0.4 x 0.24 across centred 0.06 behind the
 * head, heights -0.40 .. -0.15; rows 6..14 the head, a circle of radius 0.08 about
 * (0.01, 0.03), heights 0 .. 0.2. */
static void bust_point(int r, int k, int na, int nt, fsp_real p[3])
{
    fsp_real th = 2 * PI * k / na;
    (void)nt;
    if (r < 6) {
        p[0] = 0.01 + 0.2 * sin(th);
        p[1] = -0.40 + 0.05 * r;
        p[2] = 0.03 - 0.06 + 0.12 * cos(th);
    } else {
        p[0] = 0.01 + 0.08 * sin(th);
        p[1] = 0.025 * (r - 6);
        p[2] = 0.03 + 0.08 * cos(th);
    }
}

/* The axis of the vertices in a band of heights is their circle's centre: exactly the
 * head's (the vertices lie on its circle) from a band that holds the head alone, in a
 * frame turned about y too, the directions kept; every vertex, the torso's too, puts it
 * elsewhere. */
static void head_frame_centre_takes_the_axis_of_the_band_alone(void **state)
{
    built b;
    fsp_head_frame f, g;
    fsp_diag d;
    int k;
    (void)state;
    build(&b, 15, 48, bust_point, NULL);
    identity_frame(&f);
    f.origin[0] = 5; /* moved across y: replaced; along y: not kept either */
    f.origin[1] = 7;
    assert_ok(fsp_head_frame_centre(&f, &b.m, -0.01, 1e300, &d), &d);
    assert_near(f.origin[0], 0.01, 1e-12);
    assert_near(f.origin[1], 0, 1e-12);
    assert_near(f.origin[2], 0.03, 1e-12);
    assert_near(f.z[2], 1, 0);
    /* turned 40 degrees about y: the same axis, its own directions */
    identity_frame(&g);
    g.z[0] = sin(0.7);
    g.z[2] = cos(0.7);
    g.x[0] = cos(0.7);
    g.x[2] = -sin(0.7);
    assert_ok(fsp_head_frame_centre(&g, &b.m, -0.01, 0.3, &d), &d);
    for (k = 0; k < 3; k++)
        assert_near(g.origin[k], f.origin[k], 1e-12);
    assert_near(g.z[0], sin(0.7), 0);
    /* every vertex: the torso pulls it back */
    assert_ok(fsp_head_frame_centre(&g, &b.m, -1e300, 1e300, &d), &d);
    assert_true(g.origin[2] < 0.03 - 0.01);
    built_free(&b);
}

static void head_frame_centre_rejects_bad_bands_and_leaves_the_frame(void **state)
{
    built b;
    fsp_head_frame f, before;
    fsp_diag d;
    (void)state;
    build(&b, 15, 48, bust_point, NULL);
    test_poison(&f, sizeof f);
    before = f;
    assert_result(fsp_head_frame_centre(&f, &b.m, 0.2, 0.1, &d), FSP_E_RANGE, &d);
    assert_result(fsp_head_frame_centre(&f, &b.m, NAN, 0.1, &d), FSP_E_RANGE, &d);
    assert_memory_equal(&f, &before, sizeof f);
    identity_frame(&f);
    before = f;
    /* heights 0.26 .. 1: no vertex; 0.01 .. 0.02: none either (rows at 0.025 steps) */
    assert_result(fsp_head_frame_centre(&f, &b.m, 0.26, 1, &d), FSP_E_DEGENERATE, &d);
    assert_non_null(strstr(d.message, "0 vertices"));
    assert_result(fsp_head_frame_centre(&f, &b.m, 0.01, 0.02, &d), FSP_E_DEGENERATE, &d);
    /* one ring, all on one point across y: no circle */
    {
        int k;
        for (k = 0; k < 48; k++)
            b.m.positions[14 * 48 + k][0] = b.m.positions[14 * 48 + k][2] = 0.5;
    }
    assert_result(fsp_head_frame_centre(&f, &b.m, 0.19, 0.21, &d), FSP_E_DEGENERATE, &d);
    b.m.positions[3][2] = 1e200;
    assert_result(fsp_head_frame_centre(&f, &b.m, -1, 1, &d), FSP_E_NOT_FINITE, &d);
    assert_non_null(strstr(d.message, "vertex 4:"));
    assert_memory_equal(&f, &before, sizeof f);
    built_free(&b);
}

/* ---- windows ---- */

static void window_cells_are_the_heights_and_angles_of_those_cells(void **state)
{
    fsp_scan_window full = { 0.3, -0.2, -PI, PI - 2 * PI / 512 }, w;
    (void)state;
    assert_ok(fsp_scan_window_cells(&w, &full, 512, 512, 100, 300, 156, 356), NULL);
    assert_near(w.y_top, 0.3 - 0.5 * 100 / 511, 1e-15);
    assert_near(w.y_bottom, 0.3 - 0.5 * 300 / 511, 1e-15);
    assert_near(w.theta0, -PI + 156 * 2 * PI / 512, 1e-14);
    assert_near(w.theta1, -PI + 356 * 2 * PI / 512, 1e-14);
}

/* A 240 x 240 scan over `grid`, every sample valid: the cylinder of radius `radius` about
 * the axis above row `neck_row`, a neck `neck` times as far out from there, and from row
 * `end_row` on points near the axis (a neck cut short: the mesh's inside, 0.03 of the
 * radius). */
static void cylinder_scan_neck(const fsp_scan_window *grid, fsp_real radius, int end_row, int neck_row,
                               fsp_real neck)
{
    int g, h;
    fsp_scan_reset(&scan, 240, 240);
    for (g = 0; g < 240; g++)
        for (h = 0; h < 240; h++) {
            fsp_real y, t, r = g >= end_row ? 0.03 * radius : g >= neck_row ? neck * radius : radius;
            fsp_scan_window_from_grid(grid, 240, 240, g, h, &y, &t);
            scan.xyz[g * 240 + h][0] = r * sin(t);
            scan.xyz[g * 240 + h][1] = y;
            scan.xyz[g * 240 + h][2] = r * cos(t);
            scan.valid[g * 240 + h] = 1;
        }
}

/* The same without a neck; rows from `end_row` on near the axis when end_row < 240. */
static void cylinder_scan(const fsp_scan_window *grid, fsp_real radius, int end_row)
{
    cylinder_scan_neck(grid, radius, end_row, 240, 0.3);
}

static void window_from_landmarks_spans_4_and_3_thirds_of_the_eye_distance(void **state)
{
    /* The eyes on a cylinder of radius 0.1, 50 columns (0.6276 rad) apart: their distance
     * is the chord 2 r sin(0.3138), and a third of it is one row of parameter cells. The
     * window's top lies 4 of them above the eyes, its bottom 3 below the mouth corners,
     * whatever the eye-to-mouth distance; the columns of aligned features fall at 5/13
     * and 8/13 of C - 1 (the Greville values w = 5, 8 of 13). */
    fsp_scan_window grid = { 0.15, -0.15, -1.5, 1.5 }, w;
    fsp_landmarks lm;
    fsp_real row, col, ed = 2 * 0.1 * sin(0.5 * 3.0 * 50 / 239.0), eye_y = 0.15 - 0.3 * 80 / 239.0;
    const int C = 180;
    int mouth;
    (void)state;
    cylinder_scan(&grid, 0.1, 240);
    lm.row[FSP_RIGHT_EYE] = lm.row[FSP_LEFT_EYE] = 80;
    lm.col[FSP_RIGHT_EYE] = lm.col[FSP_RIGHT_MOUTH] = 90;
    lm.col[FSP_LEFT_EYE] = lm.col[FSP_LEFT_MOUTH] = 140;
    for (mouth = 120; mouth <= 140; mouth += 20) {
        fsp_real mouth_y = 0.15 - 0.3 * mouth / 239.0;
        lm.row[FSP_RIGHT_MOUTH] = lm.row[FSP_LEFT_MOUTH] = mouth;
        assert_ok(fsp_scan_window_from_landmarks(&w, &scan, &grid, &lm, NULL), NULL);
        assert_near(w.y_top, eye_y + 4 * ed / 3, 1e-12);
        assert_near(w.y_bottom, mouth_y - ed, 1e-12);
        fsp_scan_window_to_grid(&w, 200, C, eye_y, -1.5 + 3.0 * 90 / 239.0, &row, &col);
        assert_near(col, 5.0 / 13 * (C - 1), 1e-9);
        fsp_scan_window_to_grid(&w, 200, C, mouth_y, -1.5 + 3.0 * 140 / 239.0, &row, &col);
        assert_near(col, 8.0 / 13 * (C - 1), 1e-9);
    }
    /* The same head twice the size in every direction: the same rows and columns. */
    {
        fsp_scan_window big = { 0.3, -0.3, -1.5, 1.5 }, wb;
        fsp_real r0, c0, r1, c1;
        cylinder_scan(&big, 0.2, 240);
        assert_ok(fsp_scan_window_from_landmarks(&wb, &scan, &big, &lm, NULL), NULL);
        assert_near(wb.y_top, 2 * w.y_top, 1e-12);
        assert_near(wb.y_bottom, 2 * w.y_bottom, 1e-12);
        fsp_scan_window_to_grid(&w, 200, C, eye_y, 0, &r0, &c0);
        fsp_scan_window_to_grid(&wb, 200, C, 2 * eye_y, 0, &r1, &c1);
        assert_near(r1, r0, 1e-9);
    }
    /* Crossed eyes are not a face. */
    cylinder_scan(&grid, 0.1, 240);
    lm.col[FSP_RIGHT_EYE] = 150;
    test_poison(&w, sizeof w);
    {
        fsp_scan_window before = w;
        fsp_diag d;
        assert_result(fsp_scan_window_from_landmarks(&w, &scan, &grid, &lm, &d), FSP_E_LANDMARKS, &d);
        assert_memory_equal(&w, &before, sizeof w);
    }
}

static void window_from_landmarks_ends_at_the_chin_or_a_short_neck(void **state)
{
    /* Below row 200 the rays meet the mesh's inside near the axis: the window ends on row
     * 199, above the 3 cells below the mouth (row 130 plus ed / dy = 0.0617 / 0.001255
     * = 49.2 rows, about row 179) only when that end is higher. */
    fsp_scan_window grid = { 0.15, -0.15, -1.5, 1.5 }, w;
    fsp_landmarks lm;
    fsp_real ed = 2 * 0.1 * sin(0.5 * 3.0 * 50 / 239.0), mouth_y = 0.15 - 0.3 * 130 / 239.0;
    (void)state;
    lm.row[FSP_RIGHT_EYE] = lm.row[FSP_LEFT_EYE] = 80;
    lm.row[FSP_RIGHT_MOUTH] = lm.row[FSP_LEFT_MOUTH] = 130;
    lm.col[FSP_RIGHT_EYE] = lm.col[FSP_RIGHT_MOUTH] = 90;
    lm.col[FSP_LEFT_EYE] = lm.col[FSP_LEFT_MOUTH] = 140;
    cylinder_scan(&grid, 0.1, 200);
    assert_ok(fsp_scan_window_from_landmarks(&w, &scan, &grid, &lm, NULL), NULL);
    assert_near(w.y_bottom, mouth_y - ed, 1e-12);
    cylinder_scan(&grid, 0.1, 170);
    assert_ok(fsp_scan_window_from_landmarks(&w, &scan, &grid, &lm, NULL), NULL);
    assert_near(w.y_bottom, 0.15 - 0.3 * 169 / 239.0, 1e-12);
    /* a neck under the chin at 0.3 of the face's distance from the axis (the ICT-FaceKit
     * heads' necks lie there) ends it at the chin, the row above the neck; a front that
     * comes in to 0.6 of it (a receding chin) does not */
    cylinder_scan_neck(&grid, 0.1, 240, 160, 0.3);
    assert_ok(fsp_scan_window_from_landmarks(&w, &scan, &grid, &lm, NULL), NULL);
    assert_near(w.y_bottom, 0.15 - 0.3 * 159 / 239.0, 1e-12);
    cylinder_scan_neck(&grid, 0.1, 240, 160, 0.6);
    assert_ok(fsp_scan_window_from_landmarks(&w, &scan, &grid, &lm, NULL), NULL);
    assert_near(w.y_bottom, mouth_y - ed, 1e-12);
    /* missing samples end it too */
    cylinder_scan(&grid, 0.1, 240);
    memset(scan.valid + 165 * 240, 0, 75 * 240);
    assert_ok(fsp_scan_window_from_landmarks(&w, &scan, &grid, &lm, NULL), NULL);
    assert_near(w.y_bottom, 0.15 - 0.3 * 164 / 239.0, 1e-12);
    /* an eye opening modelled as a hole: the eye's depth from its row's nearest sample */
    cylinder_scan(&grid, 0.1, 240);
    {
        int g, h;
        for (g = 75; g <= 85; g++)
            for (h = 130; h <= 150; h++)
                scan.valid[g * 240 + h] = 0;
    }
    assert_ok(fsp_scan_window_from_landmarks(&w, &scan, &grid, &lm, NULL), NULL);
    assert_near(w.y_bottom, mouth_y - ed, 1e-12);
    /* no sample in the eyes' row at all: no eye distance, an error */
    memset(scan.valid + 80 * 240, 0, 240);
    {
        fsp_diag d;
        fsp_scan_window before = w;
        assert_result(fsp_scan_window_from_landmarks(&w, &scan, &grid, &lm, &d), FSP_E_LANDMARKS, &d);
        assert_memory_equal(&w, &before, sizeof w);
    }
}

static void window_clip_keeps_the_part_that_was_scanned(void **state)
{
    fsp_scan_window grid = { 1.0, 0.0, -1.0, 1.0 }, w = grid, before;
    int g, h;
    (void)state;
    fsp_scan_reset(&scan, 11, 21);
    for (g = 2; g <= 7; g++)
        for (h = 5; h <= 16; h++)
            scan.valid[g * 21 + h] = 1;
    assert_ok(fsp_scan_window_clip(&w, &scan, &grid), NULL);
    assert_near(w.y_top, 1.0 - 0.2, 1e-12);
    assert_near(w.y_bottom, 1.0 - 0.7, 1e-12);
    assert_near(w.theta0, -1.0 + 0.5, 1e-12);
    assert_near(w.theta1, -1.0 + 1.6, 1e-12);
    /* A window inside the valid block stays as it is. */
    w.y_top = 0.6;
    w.y_bottom = 0.4;
    w.theta0 = 0.0;
    w.theta1 = 0.3;
    before = w;
    assert_ok(fsp_scan_window_clip(&w, &scan, &grid), NULL);
    assert_memory_equal(&w, &before, sizeof w);
    /* Nothing valid there: untouched. */
    w.y_top = 0.95;
    w.y_bottom = 0.9;
    before = w;
    assert_result(fsp_scan_window_clip(&w, &scan, &grid), FSP_E_DEGENERATE, NULL);
    assert_memory_equal(&w, &before, sizeof w);
}

static void scanner_rejects_bad_sizes_windows_and_short_memory(void **state)
{
    built b;
    fsp_head_frame f;
    fsp_scan_window ok = { 0.2, 0.0, -1.0, 1.0 }, w;
    static unsigned char mem[10 * 10 * 37 + 15];
    fsp_scan small;
    fsp_diag d;
    int i;
    (void)state;
    build(&b, 5, 16, tube_point, NULL);
    identity_frame(&f);
    fsp_scan_reset(&scan, 3, 3);
    scan.valid[4] = 1;
    assert_result(fsp_scanner_scan(&scan, NULL, &b.m, &f, &ok, 1, 10, &d), FSP_E_RANGE, &d);
    assert_result(fsp_scanner_scan(&scan, NULL, &b.m, &f, &ok, 10, 513, &d), FSP_E_RANGE, &d);
    w = ok;
    w.theta1 = w.theta0;
    assert_result(fsp_scanner_scan(&scan, NULL, &b.m, &f, &w, 10, 10, &d), FSP_E_RANGE, &d);
    w = ok;
    w.y_bottom = w.y_top;
    assert_result(fsp_scanner_scan(&scan, NULL, &b.m, &f, &w, 10, 10, &d), FSP_E_RANGE, &d);
    w = ok;
    w.theta0 = NAN;
    assert_result(fsp_scanner_scan(&scan, NULL, &b.m, &f, &w, 10, 10, &d), FSP_E_RANGE, &d);
    w = ok;
    w.theta0 = -PI;
    w.theta1 = PI + 0.1; /* more than a turn */
    assert_result(fsp_scanner_scan(&scan, NULL, &b.m, &f, &w, 10, 10, &d), FSP_E_RANGE, &d);
    assert_ok(fsp_scan_init(&small, 10, 10, mem, sizeof mem), NULL);
    assert_result(fsp_scanner_scan(&small, NULL, &b.m, &f, &ok, 10, 11, &d), FSP_E_BUFFER, &d);
    assert_string_equal(d.field, "size");
    b.m.ntriangles = 0;
    assert_result(fsp_scanner_scan(&scan, NULL, &b.m, &f, &ok, 10, 10, &d), FSP_E_DEGENERATE, &d);
    /* every failure left the scan as it was */
    assert_int_equal(scan.rows, 3);
    assert_int_equal(scan.valid[4], 1);
    assert_result(fsp_scanner_full_window(&w, &b.m, &f, 1), FSP_E_RANGE, NULL);
    for (i = 0; i < b.m.nvertices; i++)
        b.m.positions[i][1] = 0.5;
    assert_result(fsp_scanner_full_window(&w, &b.m, &f, 64), FSP_E_DEGENERATE, NULL);
    assert_result(fsp_scan_window_cells(&w, &ok, 512, 512, 10, 10, 0, 5), FSP_E_RANGE, NULL);
    assert_result(fsp_scan_window_cells(&w, &ok, 512, 512, 0, 512, 0, 5), FSP_E_RANGE, NULL);
    assert_result(fsp_scan_window_cells(&w, &ok, 512, 512, -1, 5, 0, 5), FSP_E_RANGE, NULL);
    assert_result(fsp_scan_window_cells(&w, &ok, 512, 512, 0, 5, 6, 5), FSP_E_RANGE, NULL);
    built_free(&b);
}

static void legacy_scan_about_the_mesh_axis_matches_the_head_scanner_on_that_axis(void **state)
{
    /* fsp_scan_from_mesh with an axis and range, and fsp_scanner_scan with the frame about
     * the same axis, sample the same surface points (the one in mesh, the other in frame
     * coordinates: here the same, as the frame is the identity). */
    built b;
    fsp_cylinder_desc cd;
    fsp_head_frame f;
    fsp_scan_window w = { 0.18, 0.02, -1.0, 1.0 };
    static fsp_scan other;
    int i;
    (void)state;
    if (!other.xyz)
        test_scan_alloc(&other, 40, 40);
    build(&b, 21, 64, tube_point, NULL);
    memset(&cd, 0, sizeof cd);
    cd.rows = 17;
    cd.cols = 23;
    cd.range_given = 1;
    cd.y_top = 0.18;
    cd.y_bottom = 0.02;
    cd.theta0 = -1.0;
    cd.theta1 = 1.0;
    assert_ok(fsp_scan_from_mesh(&other, NULL, &b.m, &cd, NULL), NULL);
    identity_frame(&f);
    assert_ok(fsp_scanner_scan(&scan, NULL, &b.m, &f, &w, 17, 23, NULL), NULL);
    for (i = 0; i < 17 * 23; i++) {
        assert_int_equal(other.valid[i], scan.valid[i]);
        assert_near(other.xyz[i][0], scan.xyz[i][0], 1e-12);
        assert_near(other.xyz[i][1], scan.xyz[i][1], 1e-12);
        assert_near(other.xyz[i][2], scan.xyz[i][2], 1e-12);
    }
    built_free(&b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(scanner_samples_a_cylinder_at_its_radius_everywhere),
        cmocka_unit_test(scanner_samples_a_sphere_within_its_interpolation_bound),
        cmocka_unit_test(scanner_leaves_the_samples_of_a_hole_invalid),
        cmocka_unit_test(scanner_keeps_the_outermost_surface),
        cmocka_unit_test(scanner_refuses_more_overlap_than_its_work_limit),
        cmocka_unit_test(head_frame_finds_a_head_facing_any_direction),
        cmocka_unit_test(head_frame_faces_the_nose_not_a_sliver_behind_the_head),
        cmocka_unit_test(head_frame_undoes_a_sideways_lean),
        cmocka_unit_test(head_frame_finds_the_ict_head_turned_and_leant),
        cmocka_unit_test(head_frame_rejects_bad_input_and_leaves_the_frame),
        cmocka_unit_test(head_frame_centre_takes_the_axis_of_the_band_alone),
        cmocka_unit_test(head_frame_centre_rejects_bad_bands_and_leaves_the_frame),
        cmocka_unit_test(window_cells_are_the_heights_and_angles_of_those_cells),
        cmocka_unit_test(window_from_landmarks_spans_4_and_3_thirds_of_the_eye_distance),
        cmocka_unit_test(window_from_landmarks_ends_at_the_chin_or_a_short_neck),
        cmocka_unit_test(window_clip_keeps_the_part_that_was_scanned),
        cmocka_unit_test(scanner_rejects_bad_sizes_windows_and_short_memory),
        cmocka_unit_test(legacy_scan_about_the_mesh_axis_matches_the_head_scanner_on_that_axis),
    };
    test_scan_alloc(&scan, FSP_SCAN_MAX_ROWS, FSP_SCAN_MAX_COLS);
    g_work_size = fsp_head_frame_work_size(NULL);
    g_work = malloc(g_work_size);
    if (!g_work)
        return 2;
    return cmocka_run_group_tests(tests, NULL, NULL);
}
