/* tests/test_mesh.c — OBJ and VTK readers and the virtual cylindrical scanner. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

static fsp_scan scan;

typedef fsp_result (*read_fn)(fsp_mesh *, const char *, size_t, fsp_diag *);

/* Storage for a mesh of up to `nv` vertices and `nt` triangles. */
static void alloc_mesh(fsp_mesh *m, int nv, int nt, int nvt)
{
    memset(m, 0, sizeof *m);
    m->max_vertices = nv;
    m->max_triangles = nt;
    m->max_vt = nvt;
    m->positions = malloc(sizeof *m->positions * (size_t)nv);
    m->texcoords = malloc(sizeof *m->texcoords * (size_t)nv);
    m->colors = malloc(sizeof *m->colors * (size_t)nv);
    m->triangles = malloc(sizeof *m->triangles * (size_t)nt);
    m->vt = nvt ? malloc(sizeof *m->vt * (size_t)nvt) : NULL;
}

static void free_mesh(fsp_mesh *m)
{
    free(m->positions);
    free(m->texcoords);
    free(m->colors);
    free(m->triangles);
    free(m->vt);
}

/* Reads `text` from an exact-size heap copy (so ASan sees any over-read). */
static fsp_result read_exact(read_fn fn, fsp_mesh *m, const char *text, size_t len, fsp_diag *d)
{
    char *copy = malloc(len ? len : 1);
    fsp_result r;
    memcpy(copy, text, len);
    r = fn(m, copy, len, d);
    free(copy);
    return r;
}

static fsp_result read_count(read_fn fn, const char *text, fsp_diag *d, int *line)
{
    fsp_mesh m;
    fsp_result r;
    memset(&m, 0, sizeof m);
    d->line = 0;
    r = read_exact(fn, &m, text, strlen(text), d);
    *line = d->line;
    return r;
}

static const char quad_obj[] =
    "# a unit square as one quad, with texture coordinates\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
    "vn 0 0 1\n"
    "g square\n"
    "f 1/1/1 2/2/1 3/3/1 -1/-1/1\n";

static void obj_reads_vertices_fans_and_texture_coordinates(void **state)
{
    fsp_mesh m;
    fsp_diag d;
    (void)state;
    memset(&m, 0, sizeof m);
    assert_ok(read_exact(fsp_mesh_read_obj, &m, quad_obj, strlen(quad_obj), &d), &d);
    assert_int_equal(m.nvertices, 4);
    assert_int_equal(m.ntriangles, 2);
    assert_int_equal(m.nvt, 4);
    alloc_mesh(&m, 4, 2, 4);
    assert_ok(read_exact(fsp_mesh_read_obj, &m, quad_obj, strlen(quad_obj), &d), &d);
    assert_true(m.has_texcoords);
    assert_false(m.has_colors);
    /* The fan of 1 2 3 4 is (1 2 3) (1 3 4), 0-based. */
    assert_int_equal(m.triangles[0][0], 0);
    assert_int_equal(m.triangles[0][2], 2);
    assert_int_equal(m.triangles[1][1], 2);
    assert_int_equal(m.triangles[1][2], 3);
    assert_near(m.positions[2][0], 1, 0);
    assert_near(m.positions[2][1], 1, 0);
    assert_near(m.texcoords[3][0], 0, 0);
    assert_near(m.texcoords[3][1], 1, 0);
    free_mesh(&m);
}

static void obj_with_vertex_colours_and_crlf_reads_the_same(void **state)
{
    const char *lf = "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nf 1 2 3\n";
    const char *crlf = "v 0 0 0 1 0 0\r\nv 1 0 0 0 1 0\r\nv 0 1 0 0 0 1\r\nf 1 2 3\r\n";
    fsp_mesh a, b;
    fsp_diag d;
    (void)state;
    alloc_mesh(&a, 3, 1, 0);
    alloc_mesh(&b, 3, 1, 0);
    assert_ok(read_exact(fsp_mesh_read_obj, &a, lf, strlen(lf), &d), &d);
    assert_ok(read_exact(fsp_mesh_read_obj, &b, crlf, strlen(crlf), &d), &d);
    assert_true(a.has_colors);
    assert_memory_equal(a.positions, b.positions, sizeof a.positions[0] * 3);
    assert_memory_equal(a.colors, b.colors, sizeof a.colors[0] * 3);
    assert_near(a.colors[1][1], 1, 0);
    free_mesh(&a);
    free_mesh(&b);
}

static void obj_bad_input_gives_its_code_and_line(void **state)
{
    static const struct {
        const char *text;
        fsp_result want;
        int line;
    } rows[] = {
        { "", FSP_E_TRUNCATED, 0 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\n", FSP_E_MISSING, 3 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", FSP_E_RANGE, 4 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", FSP_E_RANGE, 4 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", FSP_E_SYNTAX, 4 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3x\n", FSP_E_SYNTAX, 4 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/9 2 3\n", FSP_E_RANGE, 4 },
        { "v 0 0\n", FSP_E_SYNTAX, 1 },
        { "v 0 nan 0\n", FSP_E_NOT_FINITE, 1 },
        { "v 0 0 1e999\n", FSP_E_NOT_FINITE, 1 },
        { "v 0 0 0\nv 0 -1e150 0\n", FSP_E_RANGE, 2 }, /* the scanner would square it */
        { "v 0 0 0 2 0 0\n", FSP_E_RANGE, 1 },
        { "v 0 0 0\nv 1 0 0 1 1 1\n", FSP_E_SYNTAX, 2 },
        { "v 0 0 0\nbogus 1\n", FSP_E_SYNTAX, 2 },
        { "v 0 0 0 1 2 3 4\n", FSP_E_SYNTAX, 1 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999\n", FSP_E_RANGE, 4 },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -2147483648\n", FSP_E_RANGE, 4 },
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof rows / sizeof rows[0]; i++) {
        fsp_diag d;
        int line;
        fsp_result r = read_count(fsp_mesh_read_obj, rows[i].text, &d, &line);
        if (r != rows[i].want || (rows[i].line && line != rows[i].line))
            fail_msg("row %zu: got %s line %d (%s), want %s line %d", i, fsp_result_name(r), line,
                     d.message, fsp_result_name(rows[i].want), rows[i].line);
        assert_field_once(&d);
    }
}

/* A relative index far below the first vertex is out of range on that side: the message
 * says so, not "too large". */
static void obj_index_far_below_says_before_the_first_vertex(void **state)
{
    static const char text[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -2147483648\n";
    fsp_diag d;
    int line;
    (void)state;
    assert_int_equal(read_count(fsp_mesh_read_obj, text, &d, &line), FSP_E_RANGE);
    assert_string_equal(d.field, "face");
    if (!strstr(d.message, "-2147483648") || !strstr(d.message, "before the first vertex") ||
        strstr(d.message, "too large"))
        fail_msg("message: %s", d.message);
}

static void obj_store_pass_refuses_small_buffers_and_leaves_them(void **state)
{
    fsp_mesh m;
    fsp_diag d;
    (void)state;
    alloc_mesh(&m, 3, 2, 4);
    m.positions[0][0] = 42;
    assert_result(read_exact(fsp_mesh_read_obj, &m, quad_obj, strlen(quad_obj), &d), FSP_E_BUFFER, &d);
    assert_near(m.positions[0][0], 42, 0);
    free_mesh(&m);
}

static void obj_truncated_before_the_first_face_fails(void **state)
{
    size_t len = strlen(quad_obj), k;
    const char *first_face = strstr(quad_obj, "\nf ") + 1;
    (void)state;
    for (k = 0; k < len; k++) {
        fsp_mesh m;
        fsp_diag d;
        fsp_result r;
        if (quad_obj[k] != '\n')
            continue;
        memset(&m, 0, sizeof m);
        r = read_exact(fsp_mesh_read_obj, &m, quad_obj, k + 1, &d);
        if (quad_obj + k + 1 <= first_face)
            assert_true(r != FSP_OK);
        else
            assert_ok(r, &d);
    }
}

static const char tiny_vtk[] =
    "# vtk DataFile Version 3.0\n"
    "a title with # and words\n"
    "ASCII\n"
    "DATASET POLYDATA\n"
    "POINTS 4 float\n"
    "0 0 1  1 0 1\n0 1 1\n1 1 1\n"
    "POLYGONS 2 8\n3 0 1 2\n3 1 3 2\n"
    "CELL_DATA 2\nSCALARS id int 1\nLOOKUP_TABLE default\n7 8\n"
    "POINT_DATA 4\n"
    "NORMALS n float\n0 0 1 0 0 1 0 0 1 0 0 1\n"
    "TEXTURE_COORDINATES tc 2 float\n0 0 1 0 0 1 1 1\n"
    "COLOR_SCALARS rgb 3\n1 0 0 0 1 0 0 0 1 0.5 0.5 0.5\n";

static void vtk_reads_points_polygons_and_point_data(void **state)
{
    fsp_mesh m;
    fsp_diag d;
    (void)state;
    alloc_mesh(&m, 4, 2, 0);
    assert_ok(read_exact(fsp_mesh_read_vtk, &m, tiny_vtk, strlen(tiny_vtk), &d), &d);
    assert_int_equal(m.nvertices, 4);
    assert_int_equal(m.ntriangles, 2);
    assert_true(m.has_texcoords);
    assert_true(m.has_colors);
    assert_near(m.positions[1][0], 1, 0);
    assert_near(m.positions[2][1], 1, 0);
    assert_int_equal(m.triangles[1][0], 1);
    assert_int_equal(m.triangles[1][1], 3);
    assert_near(m.texcoords[3][0], 1, 0);
    assert_near(m.texcoords[2][1], 1, 0);
    assert_near(m.colors[3][2], 0.5, 0);
    free_mesh(&m);
}

/* Replaces the first occurrence of `from` in tiny_vtk by `to`. */
static char *edit(const char *from, const char *to)
{
    static char buf[2048];
    const char *at = strstr(tiny_vtk, from);
    size_t k = (size_t)(at - tiny_vtk);
    memcpy(buf, tiny_vtk, k);
    strcpy(buf + k, to);
    strcat(buf, at + strlen(from));
    return buf;
}

static void vtk_bad_input_gives_its_code_and_line(void **state)
{
    struct row {
        const char *from, *to;
        fsp_result want;
        int line;
    } rows[] = {
        { "# vtk DataFile", "# VTK DataFile", FSP_E_MAGIC, 1 },
        { "Version 3.0", "Version 9.0", FSP_E_VERSION, 1 },
        { "ASCII", "BINARY", FSP_E_UNSUPPORTED, 3 },
        { "POLYDATA", "STRUCTURED_GRID", FSP_E_UNSUPPORTED, 4 },
        { "POINTS 4", "POINTS 99999999999", FSP_E_TOO_LARGE, 5 },
        { "POINTS 4", "POINTS 5", FSP_E_SYNTAX, 9 },
        { "3 1 3 2", "3 1 4 2", FSP_E_RANGE, 11 },
        { "POLYGONS 2 8", "POLYGONS 2 9", FSP_E_SYNTAX, 11 },
        { "0 1 1\n", "0 nan 1\n", FSP_E_NOT_FINITE, 7 },
        { "POINT_DATA 4", "POINT_DATA 5", FSP_E_RANGE, 16 },
        { "COLOR_SCALARS rgb 3\n1 0 0", "COLOR_SCALARS rgb 3\n7 0 0", FSP_E_RANGE, 22 },
        { "CELL_DATA 2", "FIELD x 1", FSP_E_UNSUPPORTED, 12 },
        { "POLYGONS 2 8\n3 0 1 2\n3 1 3 2\n", "TRIANGLE_STRIPS 1 5\n4 0 1 2 3\n", FSP_E_UNSUPPORTED, 9 },
        { "LOOKUP_TABLE default", "LOOKUP default", FSP_E_SYNTAX, 0 },
        { "POLYGONS", "HEXAGONS", FSP_E_SYNTAX, 9 },
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof rows / sizeof rows[0]; i++) {
        fsp_diag d;
        int line;
        fsp_result r = read_count(fsp_mesh_read_vtk, edit(rows[i].from, rows[i].to), &d, &line);
        if (r != rows[i].want || (rows[i].line && line != rows[i].line))
            fail_msg("row %zu: got %s line %d (%s), want %s line %d", i, fsp_result_name(r), line,
                     d.message, fsp_result_name(rows[i].want), rows[i].line);
        assert_field_once(&d);
    }
    {
        fsp_mesh m;
        fsp_diag d;
        const char *bad = edit("COLOR_SCALARS rgb 3\n1 0 0", "COLOR_SCALARS rgb 3\n7 0 0");
        alloc_mesh(&m, 4, 2, 0);
        assert_result(read_exact(fsp_mesh_read_vtk, &m, bad, strlen(bad), &d), FSP_E_RANGE, &d);
        free_mesh(&m);
    }
}

static void vtk_truncated_before_its_polygons_end_fails_and_crlf_reads_the_same(void **state)
{
    size_t len = strlen(tiny_vtk), k, j = 0;
    const char *poly_end = strstr(tiny_vtk, "CELL_DATA");
    char crlf[4096];
    fsp_mesh a, b;
    fsp_diag d;
    (void)state;
    for (k = 0; k + 1 < len; k++) {
        fsp_mesh m;
        fsp_result r;
        memset(&m, 0, sizeof m);
        r = read_exact(fsp_mesh_read_vtk, &m, tiny_vtk, k, &d);
        /* Before the polygons are complete every prefix fails; after, only cuts inside an
         * attribute's values do. */
        if (tiny_vtk + k < poly_end - 1)
            assert_true(r != FSP_OK);
    }
    for (k = 0; k < len; k++) {
        if (tiny_vtk[k] == '\n')
            crlf[j++] = '\r';
        crlf[j++] = tiny_vtk[k];
    }
    alloc_mesh(&a, 4, 2, 0);
    alloc_mesh(&b, 4, 2, 0);
    assert_ok(read_exact(fsp_mesh_read_vtk, &a, tiny_vtk, len, &d), &d);
    assert_ok(read_exact(fsp_mesh_read_vtk, &b, crlf, j, &d), &d);
    assert_memory_equal(a.positions, b.positions, sizeof a.positions[0] * 4);
    assert_memory_equal(a.texcoords, b.texcoords, sizeof a.texcoords[0] * 4);
    free_mesh(&a);
    free_mesh(&b);
}


static const char square_ply[] =
    "ply\nformat ascii 1.0\ncomment a square with colours and texture coordinates\n"
    "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
    "property uchar red\nproperty uchar green\nproperty uchar blue\n"
    "property float s\nproperty float t\nproperty float confidence\n"
    "element face 1\nproperty list uchar int vertex_indices\n"
    "element note 1\nproperty list uchar uchar text\n"
    "end_header\n"
    "0 0 0 255 0 0 0 0 1\n1 0 0 0 255 0 1 0 1\n1 1 0 0 0 255 1 1 1\n0 1 0 51 51 51 0 1 1\n"
    "4 0 1 2 3\n2 7 9\n";

/* The same square written as binary, in either byte order. */
static size_t binary_square(char *out, int big)
{
    const char *hdr_le = "ply\nformat binary_little_endian 1.0\n", *hdr_be = "ply\nformat binary_big_endian 1.0\n";
    const char *rest = "element vertex 4\nproperty double x\nproperty double y\nproperty double z\n"
                       "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                       "property float s\nproperty float t\nproperty float confidence\n"
                       "element face 1\nproperty list uchar int vertex_indices\n"
                       "element note 1\nproperty list uchar uchar text\nend_header\n";
    static const double xyz[4][3] = { { 0, 0, 0 }, { 1, 0, 0 }, { 1, 1, 0 }, { 0, 1, 0 } };
    static const unsigned char rgb[4][3] = { { 255, 0, 0 }, { 0, 255, 0 }, { 0, 0, 255 }, { 51, 51, 51 } };
    static const float st[4][3] = { { 0, 0, 1 }, { 1, 0, 1 }, { 1, 1, 1 }, { 0, 1, 1 } };
    size_t n = 0;
    int v, k, b;
#define PUT(ptr, size)                                                     \
    do {                                                                   \
        const unsigned char *q_ = (const unsigned char *)(ptr);            \
        for (b = 0; b < (size); b++)                                       \
            out[n++] = (char)q_[big ? (size) - 1 - b : b];                 \
    } while (0)
    strcpy(out, big ? hdr_be : hdr_le);
    strcat(out, rest);
    n = strlen(out);
    for (v = 0; v < 4; v++) {
        for (k = 0; k < 3; k++)
            PUT(&xyz[v][k], 8);
        for (k = 0; k < 3; k++)
            out[n++] = (char)rgb[v][k];
        for (k = 0; k < 3; k++)
            PUT(&st[v][k], 4);
    }
    out[n++] = 4;
    for (v = 0; v < 4; v++) {
        int32_t i = v;
        PUT(&i, 4);
    }
    out[n++] = 2;
    out[n++] = 7;
    out[n++] = 9;
#undef PUT
    return n;
}

static void ply_ascii_and_both_binary_orders_read_the_same_square(void **state)
{
    char bin[2048];
    fsp_mesh a, b;
    fsp_diag d;
    size_t n;
    int big;
    (void)state;
    alloc_mesh(&a, 4, 2, 0);
    assert_ok(read_exact(fsp_mesh_read_ply, &a, square_ply, strlen(square_ply), &d), &d);
    assert_int_equal(a.nvertices, 4);
    assert_int_equal(a.ntriangles, 2);
    assert_true(a.has_colors);
    assert_true(a.has_texcoords);
    assert_near(a.colors[3][0], 0.2, 1e-7); /* 51 / 255 */
    assert_near(a.colors[1][1], 1.0, 0);
    assert_near(a.texcoords[2][1], 1.0, 0);
    assert_int_equal(a.triangles[1][1], 2);
    assert_int_equal(a.triangles[1][2], 3);
    for (big = 0; big <= 1; big++) {
        n = binary_square(bin, big);
        alloc_mesh(&b, 4, 2, 0);
        assert_ok(read_exact(fsp_mesh_read_ply, &b, bin, n, &d), &d);
        assert_memory_equal(a.positions, b.positions, sizeof a.positions[0] * 4);
        assert_memory_equal(a.colors, b.colors, sizeof a.colors[0] * 4);
        assert_memory_equal(a.texcoords, b.texcoords, sizeof a.texcoords[0] * 4);
        assert_memory_equal(a.triangles, b.triangles, sizeof a.triangles[0] * 2);
        /* Every cut of the binary data is truncated. */
        {
            size_t data = (size_t)(strstr(bin, "end_header\n") - bin) + 11, k;
            for (k = data; k < n; k++) {
                fsp_mesh c;
                memset(&c, 0, sizeof c);
                assert_result(read_exact(fsp_mesh_read_ply, &c, bin, k, &d), FSP_E_TRUNCATED, &d);
            }
        }
        free_mesh(&b);
    }
    free_mesh(&a);
}

/* A fault deep in binary data is placed by its element and index, not by a line: the only
 * line there is, end_header's, says nothing about where the fault is. 3 vertices, 2000
 * triangles, face 1234 naming vertex 99999. */
static void ply_binary_fault_names_its_element_and_index(void **state)
{
    static char bin[512 + 2000 * 13];
    const char *hdr = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty int x\n"
                      "property int y\nproperty int z\nelement face 2000\n"
                      "property list uchar int vertex_indices\nend_header\n";
    size_t n = strlen(hdr);
    int v, f, k, b;
    fsp_mesh m;
    fsp_diag d;
    fsp_result r;
    (void)state;
    memcpy(bin, hdr, n);
    for (v = 0; v < 3; v++)
        for (k = 0; k < 3; k++)
            for (b = 0; b < 4; b++)
                bin[n++] = (char)(b == 0 && k == v); /* int32 little endian: 1 or 0 */
    for (f = 0; f < 2000; f++) {
        bin[n++] = 3;
        for (k = 0; k < 3; k++) {
            long i = f == 1234 && k == 1 ? 99999 : k;
            for (b = 0; b < 4; b++)
                bin[n++] = (char)((i >> (8 * b)) & 0xff);
        }
    }
    memset(&m, 0, sizeof m);
    memset(&d, 0x55, sizeof d);
    d.message[sizeof d.message - 1] = '\0';
    r = read_exact(fsp_mesh_read_ply, &m, bin, n, &d);
    assert_int_equal(r, FSP_E_RANGE);
    assert_int_equal(d.line, 0);
    assert_int_equal(d.index, 1234);
    assert_string_equal(d.field, "face");
    assert_non_null(strstr(d.message, "face 1234: vertex index 99999 is outside 0..2"));
}

static void ply_bad_input_gives_its_code_and_line(void **state)
{
    static const struct {
        const char *text;
        fsp_result want;
        int line;
    } rows[] = {
        { "", FSP_E_TRUNCATED, 1 },
        { "plyx\n", FSP_E_MAGIC, 1 },
        { "ply\nformat ascii 2.0\n", FSP_E_VERSION, 2 },
        { "ply\nformat utf8 1.0\n", FSP_E_UNSUPPORTED, 2 },
        { "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n", FSP_E_TRUNCATED, 4 },
        { "ply\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n", FSP_E_MISSING, 6 },
        { "ply\nformat ascii 1.0\nproperty float x\n", FSP_E_SYNTAX, 3 },
        { "ply\nformat ascii 1.0\nelement vertex 99999999999\n", FSP_E_TOO_LARGE, 3 },
        { "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\n", FSP_E_SYNTAX, 4 },
        { "ply\nformat ascii 1.0\nelement vertex 1\nproperty float y\nend_header\n0\n", FSP_E_MISSING, 5 },
        { "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
          "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
          FSP_E_RANGE, 13 },
        { "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
          "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n",
          FSP_E_SYNTAX, 13 },
        { "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
          "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n",
          FSP_E_NOT_FINITE, 11 },
        { "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
          "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n5\n",
          FSP_E_SYNTAX, 14 },
        { "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
          "property uchar red\nend_header\n0 0 0 300\n", FSP_E_RANGE, 9 },
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof rows / sizeof rows[0]; i++) {
        fsp_diag d;
        int line;
        fsp_result r = read_count(fsp_mesh_read_ply, rows[i].text, &d, &line);
        if (r != rows[i].want || (rows[i].line && line != rows[i].line))
            fail_msg("row %zu: got %s line %d (%s), want %s line %d", i, fsp_result_name(r), line,
                     d.message, fsp_result_name(rows[i].want), rows[i].line);
        assert_field_once(&d);
    }
}


static void polygons_are_kept_as_the_file_gives_them(void **state)
{
    /* The quad of quad_obj is one face of four corners on line 12; with no triangle
     * buffer only the polygons are stored. The PLY square likewise, line 0 for none. */
    fsp_mesh m;
    fsp_diag d;
    int start[2], verts[4], line[1];
    (void)state;
    memset(&m, 0, sizeof m);
    assert_ok(read_exact(fsp_mesh_read_obj, &m, quad_obj, strlen(quad_obj), &d), &d);
    assert_int_equal(m.nfaces, 1);
    assert_int_equal(m.nindices, 4);
    m.positions = malloc(sizeof *m.positions * 4);
    m.max_vertices = 4;
    m.face_start = start;
    m.face_vertices = verts;
    m.face_line = line;
    m.max_faces = 1;
    m.max_indices = 4;
    assert_ok(read_exact(fsp_mesh_read_obj, &m, quad_obj, strlen(quad_obj), &d), &d);
    assert_int_equal(start[0], 0);
    assert_int_equal(start[1], 4);
    assert_int_equal(verts[0], 0);
    assert_int_equal(verts[3], 3); /* "-1" is the last vertex */
    assert_int_equal(line[0], 12);
    assert_int_equal(m.ntriangles, 2);
    m.max_indices = 3;
    assert_result(read_exact(fsp_mesh_read_obj, &m, quad_obj, strlen(quad_obj), &d), FSP_E_BUFFER, &d);
    m.max_indices = 4;
    assert_ok(read_exact(fsp_mesh_read_ply, &m, square_ply, strlen(square_ply), &d), &d);
    assert_int_equal(m.nfaces, 1);
    assert_int_equal(verts[2], 2);
    assert_int_equal(line[0], 23);
    free(m.positions);
}

/* A closed cylinder of radius `r` around the y axis, n segments x 4 rings. */
static void cylinder(fsp_mesh *m, int base_v, int base_t, double r, int n)
{
    int i, k;
    for (k = 0; k < 4; k++)
        for (i = 0; i < n; i++) {
            double a = -3.141592653589793 + 6.283185307179586 * i / n;
            double *p = m->positions[base_v + k * n + i];
            p[0] = r * sin(a);
            p[1] = 0.5 - k / 3.0;
            p[2] = r * cos(a);
        }
    for (k = 0; k < 3; k++)
        for (i = 0; i < n; i++) {
            uint32_t a = (uint32_t)(base_v + k * n + i), b = (uint32_t)(base_v + k * n + (i + 1) % n);
            uint32_t *t0 = m->triangles[base_t + 2 * (k * n + i)], *t1 = t0 + 3;
            t0[0] = a;
            t0[1] = a + (uint32_t)n;
            t0[2] = b;
            t1[0] = b;
            t1[1] = a + (uint32_t)n;
            t1[2] = b + (uint32_t)n;
        }
}

/* ---- OBJ materials and MTL ---- */

static int span_is(const char *buf, const fsp_text_span *sp, const char *want)
{
    return sp->len == strlen(want) && !memcmp(buf + sp->off, want, sp->len);
}

/* usemtl x before 2 faces and again before 1, y before 4: y is used most. Names are the
 * rest of their line: quotes dropped, spaces kept, a comment and CR cut off. */
static void obj_materials_name_the_libraries_and_the_most_used_material(void **state)
{
    const char *src = "v 0 0 0\nv 1 0 0\nv 0 1 0\nmtllib \"my lib.mtl\"\r\nmtllib b.mtl # second\n"
                      "usemtl x\nf 1 2 3\nf 1 2 3\nusemtl  y z \nf 1 2 3\nf 1 2 3\nf 1 2 3\nf 1 2 3\n"
                      "usemtl x\nf 1 2 3\n";
    char *buf = test_exact_copy(src, strlen(src));
    fsp_obj_materials m;
    fsp_diag d;
    (void)state;
    test_poison(&m, sizeof m);
    assert_ok(fsp_obj_read_materials(&m, buf, strlen(src), &d), &d);
    assert_int_equal(m.nlibs, 2);
    assert_true(span_is(buf, &m.lib[0], "my lib.mtl"));
    assert_int_equal(m.lib[0].line, 4);
    assert_true(span_is(buf, &m.lib[1], "b.mtl"));
    assert_int_equal(m.nmaterials, 2);
    assert_true(span_is(buf, &m.material[0], "x"));
    assert_true(span_is(buf, &m.material[1], "y z"));
    assert_int_equal(m.material[1].line, 9);
    assert_int_equal(m.faces[0], 3);
    assert_int_equal(m.faces[1], 4);
    assert_int_equal(m.most, 1);
    free(buf);
    /* none at all */
    assert_ok(fsp_obj_read_materials(&m, "v 0 0 0\n", 8, &d), &d);
    assert_int_equal(m.nlibs, 0);
    assert_int_equal(m.most, -1);
}

static void obj_materials_without_a_name_give_their_line(void **state)
{
    fsp_obj_materials m;
    fsp_diag d;
    (void)state;
    assert_result(fsp_obj_read_materials(&m, "v 0 0 0\nmtllib   # x\n", 20, &d), FSP_E_SYNTAX, &d);
    assert_int_equal(d.line, 2);
    assert_string_equal(d.field, "mtllib");
    assert_result(fsp_obj_read_materials(&m, "usemtl a\nf 1 2 3\nusemtl\n", 24, &d), FSP_E_SYNTAX, &d);
    assert_int_equal(d.line, 3);
    assert_string_equal(d.field, "usemtl");
}

/* The map of the named material, its options skipped whatever their number of values;
 * the first material of a name wins; NULL asks for the first material with a map. */
static void mtl_finds_the_map_of_its_material_past_its_options(void **state)
{
    const char *src = "# made by hand\nnewmtl plain\nKd 1 0 0\nillum 2\n"
                      "newmtl skin\nKa 0 0 0\nmap_Kd -o 0.5 0.5 -s 2 -bm 1 -clamp on -imfchan r -mm 0 1 tex/a b.png\n"
                      "map_Ks spec.png\nPr 0.5\nnewmtl skin\nmap_Kd other.png\n"
                      "newmtl eyes\r\nmap_Kd \"eye s.jpg\"\r\n";
    char *buf = test_exact_copy(src, strlen(src));
    fsp_mtl_texture t;
    fsp_diag d;
    (void)state;
    test_poison(&t, sizeof t);
    assert_ok(fsp_mtl_find_texture(&t, buf, strlen(src), "skin", 4, &d), &d);
    assert_int_equal(t.material_line, 5);
    assert_true(span_is(buf, &t.map, "tex/a b.png"));
    assert_int_equal(t.map.line, 7);
    assert_int_equal(t.unknown, 0);
    assert_ok(fsp_mtl_find_texture(&t, buf, strlen(src), "eyes", 4, &d), &d);
    assert_true(span_is(buf, &t.map, "eye s.jpg"));
    assert_ok(fsp_mtl_find_texture(&t, buf, strlen(src), "plain", 5, &d), &d);
    assert_int_equal(t.material_line, 2);
    assert_int_equal(t.map.len, 0);
    assert_ok(fsp_mtl_find_texture(&t, buf, strlen(src), "skinny", 6, &d), &d);
    assert_int_equal(t.material_line, 0);
    assert_ok(fsp_mtl_find_texture(&t, buf, strlen(src), NULL, 0, &d), &d);
    assert_int_equal(t.material_line, 5);
    assert_true(span_is(buf, &t.map, "tex/a b.png"));
    free(buf);
    /* -s with one value, then a name that looks like neither option nor number */
    assert_ok(fsp_mtl_find_texture(&t, "newmtl a\nmap_Kd -s 2 x.png\n", 27, "a", 1, &d), &d);
    assert_int_equal(t.map.len, 5);
}

/* The bad-input table: each row replaces the map line of a good file. */
static void mtl_bad_input_gives_its_code_line_and_field(void **state)
{
    struct row {
        const char *line, *field;
    } rows[] = {
        { "map_Kd", "map_Kd" },            { "map_Kd -s", "map_Kd" },
        { "map_Kd -s x.png", "map_Kd" },   { "map_Kd -mm 1 x.png", "map_Kd" },
        { "map_Kd -zz 1 a.png", "map_Kd" }, { "map_Kd -clamp", "map_Kd" },
        { "map_Kd -o 1 2 3", "map_Kd" },   { "newmtl", "newmtl" },
        { "newmtl \"\"", "newmtl" },
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof rows / sizeof rows[0]; i++) {
        char src[128], *buf;
        fsp_mtl_texture t;
        fsp_diag d;
        fsp_result r;
        size_t n = (size_t)snprintf(src, sizeof src, "newmtl a\r\nKd 1 1 1\r\n%s\r\nKs 0 0 0\r\n", rows[i].line);
        buf = test_exact_copy(src, n);
        memset(&d, 0, sizeof d);
        r = fsp_mtl_find_texture(&t, buf, n, "a", 1, &d);
        if (r != FSP_E_SYNTAX || d.line != 3 || strcmp(d.field, rows[i].field))
            fail_msg("row %zu '%s': got %s line %d field %s (%s)", i, rows[i].line, fsp_result_name(r),
                     d.line, d.field, d.message);
        free(buf);
    }
}

/* Statements the reader does not know are counted, the first one's line kept; the file
 * truncated anywhere reads, or (cut inside a name-less `newmtl` or `map_Kd`) gives its
 * line, never reading past the end. */
static void mtl_counts_unknown_statements_and_reads_any_prefix(void **state)
{
    const char *src = "newmtl a\nKd 1 1 1\nfrobnicate 1\nmap_Kd a.png\nzork\n";
    fsp_mtl_texture t;
    fsp_diag d;
    size_t n;
    (void)state;
    assert_ok(fsp_mtl_find_texture(&t, src, strlen(src), "a", 1, &d), &d);
    assert_int_equal(t.unknown, 2);
    assert_int_equal(t.unknown_line, 3);
    for (n = 0; n <= strlen(src); n++) {
        char *buf = test_exact_copy(src, n);
        fsp_result r = fsp_mtl_find_texture(&t, buf, n, "a", 1, &d);
        if (r == FSP_OK)
            assert_true(t.map.off + t.map.len <= n);
        else if (r != FSP_E_SYNTAX || d.line < 1)
            fail_msg("prefix %zu: %s line %d", n, fsp_result_name(r), d.line);
        free(buf);
    }
}

static void scanner_samples_a_cylinder_at_its_radius_keeping_the_outermost(void **state)
{
    fsp_mesh m;
    fsp_cylinder_desc d;
    fsp_diag dg;
    int i, n = 64, valid = 0;
    (void)state;
    alloc_mesh(&m, 8 * n, 12 * n, 0);
    cylinder(&m, 0, 0, 2.0, n);
    cylinder(&m, 4 * n, 6 * n, 1.0, n); /* an inner cylinder: hidden */
    m.nvertices = 8 * n;
    m.ntriangles = 12 * n;
    memset(&d, 0, sizeof d);
    d.rows = 30;
    d.cols = 40;
    d.range_given = 1;
    d.y_top = 0.4;
    d.y_bottom = -0.4;
    d.theta0 = -1.5;
    d.theta1 = 1.5;
    assert_ok(fsp_scan_from_mesh(&scan, NULL, &m, &d, &dg), &dg);
    for (i = 0; i < 30 * 40; i++) {
        const double *p = scan.xyz[i];
        if (!scan.valid[i])
            continue;
        valid++;
        /* Linear interpolation of r over triangles whose corners all have r = 2. */
        assert_near(sqrt(p[0] * p[0] + p[2] * p[2]), 2.0, 1e-12);
        assert_near(p[1], 0.4 - 0.8 * (i / 40) / 29.0, 1e-12);
        assert_near(atan2(p[0], p[2]), -1.5 + 3.0 * (i % 40) / 39.0, 1e-12);
    }
    assert_int_equal(valid, 30 * 40);
    /* Column 0 is on the subject's right: negative x for a face looking along +z. */
    assert_true(scan.xyz[15 * 40][0] < 0);
    free_mesh(&m);
}

static void scanner_without_triangles_is_degenerate(void **state)
{
    fsp_mesh m;
    (void)state;
    alloc_mesh(&m, 3, 1, 0);
    m.nvertices = 3;
    m.ntriangles = 0;
    memset(m.positions, 0, sizeof m.positions[0] * 3);
    assert_result(fsp_scan_from_mesh(&scan, NULL, &m, NULL, NULL), FSP_E_DEGENERATE, NULL);
    free_mesh(&m);
}

static char *read_data(const char *path, size_t *len)
{
    char *buf = test_read_file(path, len);
    if (!buf) {
        char alt[512];
        snprintf(alt, sizeof alt, "../%s", path);
        buf = test_read_file(alt, len);
    }
    return buf;
}

static void fran_imports_with_grid_nodes_on_the_scan_points(void **state)
{
    /* Fran is 45 columns x 49 rows of points on a cylinder around the y axis (column
     * index = point / 49, y rising with point % 49, angle falling with the column). A
     * 49 x 45 grid over the same ranges puts every node on a point. */
    size_t len;
    char *buf = read_data("data/fran/fran_cut.vtk", &len);
    fsp_mesh m;
    fsp_cylinder_desc d;
    fsp_diag dg;
    int g, h;
    (void)state;
    assert_non_null(buf);
    memset(&m, 0, sizeof m);
    assert_ok(fsp_mesh_read_vtk(&m, buf, len, &dg), &dg);
    assert_int_equal(m.nvertices, 2205);
    assert_int_equal(m.ntriangles, 4224);
    alloc_mesh(&m, 2205, 4224, 0);
    assert_ok(fsp_mesh_read_vtk(&m, buf, len, &dg), &dg);
    /* The first point and texture coordinate as the file states them. */
    assert_near(m.positions[0][1], -0.2048, 1e-12);
    assert_near(m.positions[0][2], -0.090616, 1e-12);
    assert_near(m.texcoords[0][0], 0.232877, 1e-12);
    assert_near(m.texcoords[0][1], 0.35225, 1e-12);
    memset(&d, 0, sizeof d);
    d.rows = 49;
    d.cols = 45;
    assert_ok(fsp_scan_from_mesh(&scan, NULL, &m, &d, &dg), &dg);
    assert_int_equal(fsp_scan_count_valid(&scan), 2205);
    for (g = 0; g < 49; g++)
        for (h = 0; h < 45; h++) {
            const double *p = m.positions[(44 - h) * 49 + (48 - g)], *q = scan.xyz[g * 45 + h];
            assert_near(q[0], p[0], 2e-6);
            assert_near(q[1], p[1], 2e-6);
            assert_near(q[2], p[2], 2e-6);
        }
    free_mesh(&m);
    free(buf);
}

static void ict_neutral_mesh_reads_when_the_shared_data_is_present(void **state)
{
    const char *dir = test_shared_data();
    char path[512];
    size_t len;
    char *buf;
    fsp_mesh m;
    fsp_diag d;
    (void)state;
    if (!dir || getenv("FSP_SANITIZED")) {
        print_message("skipped: %s\n", dir ? "slow under the sanitizers" : "../shared/data is absent");
        skip();
    }
    snprintf(path, sizeof path, "%s/ict/generic_neutral_mesh.obj", dir);
    buf = test_read_file(path, &len);
    if (!buf) {
        print_message("skipped: %s is absent\n", path);
        skip();
    }
    memset(&m, 0, sizeof m);
    assert_ok(fsp_mesh_read_obj(&m, buf, len, &d), &d);
    assert_true(m.nvertices > 20000);
    assert_true(m.ntriangles > 20000);
    free(buf);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(obj_reads_vertices_fans_and_texture_coordinates),
        cmocka_unit_test(obj_with_vertex_colours_and_crlf_reads_the_same),
        cmocka_unit_test(obj_bad_input_gives_its_code_and_line),
        cmocka_unit_test(obj_index_far_below_says_before_the_first_vertex),
        cmocka_unit_test(obj_store_pass_refuses_small_buffers_and_leaves_them),
        cmocka_unit_test(obj_truncated_before_the_first_face_fails),
        cmocka_unit_test(vtk_reads_points_polygons_and_point_data),
        cmocka_unit_test(vtk_bad_input_gives_its_code_and_line),
        cmocka_unit_test(vtk_truncated_before_its_polygons_end_fails_and_crlf_reads_the_same),
        cmocka_unit_test(ply_ascii_and_both_binary_orders_read_the_same_square),
        cmocka_unit_test(ply_bad_input_gives_its_code_and_line),
        cmocka_unit_test(ply_binary_fault_names_its_element_and_index),
        cmocka_unit_test(polygons_are_kept_as_the_file_gives_them),
        cmocka_unit_test(obj_materials_name_the_libraries_and_the_most_used_material),
        cmocka_unit_test(obj_materials_without_a_name_give_their_line),
        cmocka_unit_test(mtl_finds_the_map_of_its_material_past_its_options),
        cmocka_unit_test(mtl_bad_input_gives_its_code_line_and_field),
        cmocka_unit_test(mtl_counts_unknown_statements_and_reads_any_prefix),
        cmocka_unit_test(scanner_samples_a_cylinder_at_its_radius_keeping_the_outermost),
        cmocka_unit_test(scanner_without_triangles_is_degenerate),
        cmocka_unit_test(fran_imports_with_grid_nodes_on_the_scan_points),
        cmocka_unit_test(ict_neutral_mesh_reads_when_the_shared_data_is_present),
    };
    test_scan_alloc(&scan, FSP_SCAN_MAX_ROWS, FSP_SCAN_MAX_COLS);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
