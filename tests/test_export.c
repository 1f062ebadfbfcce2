/* tests/test_export.c — the OBJ / PLY / GLB writers of tools/features/export.c, re-read by
 * small independent readers here and compared with fsp_mask_tessellate called directly. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "export.h"
#include "files.h"
#include "testutil.h"

#define NU 9
#define NW 12

static void cylinder_mask(fsp_mask *m)
{
    int r, c;
    fsp_mask_init(m);
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++) {
            double th = (c - 7.5) * 0.2, y = (6.0 - r) * 0.25;
            m->cp[r][c][0] = 1.2 * sin(th);
            m->cp[r][c][1] = y;
            m->cp[r][c][2] = 1.2 * cos(th);
            m->cp[r][c][3] = c / 15.0;
            m->cp[r][c][4] = r / 12.0;
        }
    fsp_mask_default_trims(m);
}

/* The reference: the core's tessellation of the whole grid (the writers are tested on
 * the mesh without holes; the holes cut along the trims are tested below). */
typedef struct ref_mesh {
    float pos[NU * NW * 3], nrm[NU * NW * 3], tex[NU * NW * 2];
    uint32_t idx[6 * (NU - 1) * (NW - 1)];
    int ntris;
    float lo[3], hi[3];
} ref_mesh;

static void reference(ref_mesh *r, const fsp_mask *m)
{
    fsp_tess t;
    int i, k;
    memset(&t, 0, sizeof t);
    t.nu = NU;
    t.nw = NW;
    t.skip_trimmed = 0;
    t.positions = r->pos;
    t.normals = r->nrm;
    t.texcoords = r->tex;
    t.indices = r->idx;
    r->ntris = fsp_mask_tessellate(m, &t);
    assert_int_equal(r->ntris, 2 * (NU - 1) * (NW - 1));
    for (k = 0; k < 3; k++) {
        r->lo[k] = 1e30f;
        r->hi[k] = -1e30f;
    }
    for (i = 0; i < NU * NW; i++)
        for (k = 0; k < 3; k++) {
            if (r->pos[3 * i + k] < r->lo[k])
                r->lo[k] = r->pos[3 * i + k];
            if (r->pos[3 * i + k] > r->hi[k])
                r->hi[k] = r->pos[3 * i + k];
        }
}

static char *capture(size_t *len, int kind, const tool_mesh *m, const tool_gltf_desc *d)
{
    char *buf = NULL;
    FILE *f = open_memstream(&buf, len);
    assert_non_null(f);
    if (kind == 0)
        assert_int_equal(tool_write_obj(f, m, NULL), 0);
    else if (kind == 1)
        assert_int_equal(tool_write_ply(f, m, NULL), 0);
    else
        assert_int_equal(tool_write_gltf(f, m, d), 0);
    fclose(f);
    return buf;
}

static void obj_reread_gives_the_tessellation(void **state)
{
    static ref_mesh ref;
    fsp_mask m;
    tool_mesh mesh;
    char *text, *line, *save = NULL;
    size_t len;
    int nv = 0, nvt = 0, nvn = 0, nf = 0, k;
    float lo[3] = { 1e30f, 1e30f, 1e30f }, hi[3] = { -1e30f, -1e30f, -1e30f };
    (void)state;
    cylinder_mask(&m);
    reference(&ref, &m);
    assert_int_equal(tool_mesh_build_trims(&mesh, &m, NU, NW, 0), 0);
    text = capture(&len, 0, &mesh, NULL);
    for (line = strtok_r(text, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        if (!strncmp(line, "v ", 2)) {
            double x, y, z;
            assert_int_equal(sscanf(line + 2, "%lf %lf %lf", &x, &y, &z), 3);
            assert_near(x, ref.pos[3 * nv], 1e-7);
            assert_near(y, ref.pos[3 * nv + 1], 1e-7);
            assert_near(z, ref.pos[3 * nv + 2], 1e-7);
            lo[0] = fminf(lo[0], (float)x); hi[0] = fmaxf(hi[0], (float)x);
            lo[1] = fminf(lo[1], (float)y); hi[1] = fmaxf(hi[1], (float)y);
            lo[2] = fminf(lo[2], (float)z); hi[2] = fmaxf(hi[2], (float)z);
            nv++;
        } else if (!strncmp(line, "vt ", 3)) {
            double s, t;
            assert_int_equal(sscanf(line + 3, "%lf %lf", &s, &t), 2);
            assert_near(s, ref.tex[2 * nvt], 1e-7);
            assert_near(t, 1.0 - ref.tex[2 * nvt + 1], 1e-7); /* OBJ's origin is bottom left */
            nvt++;
        } else if (!strncmp(line, "vn ", 3)) {
            double x, y, z;
            assert_int_equal(sscanf(line + 3, "%lf %lf %lf", &x, &y, &z), 3);
            assert_near(x * x + y * y + z * z, 1.0, 1e-5);
            nvn++;
        } else if (!strncmp(line, "f ", 2)) {
            unsigned a[3], b[3], c[3];
            assert_int_equal(sscanf(line + 2, "%u/%u/%u %u/%u/%u %u/%u/%u", &a[0], &b[0], &c[0],
                                    &a[1], &b[1], &c[1], &a[2], &b[2], &c[2]), 9);
            for (k = 0; k < 3; k++) {
                assert_int_equal(a[k], b[k]);
                assert_int_equal(a[k], c[k]);
                assert_int_equal(a[k] - 1, ref.idx[3 * nf + k]);
            }
            nf++;
        }
    }
    assert_int_equal(nv, NU * NW);
    assert_int_equal(nvt, NU * NW);
    assert_int_equal(nvn, NU * NW);
    assert_int_equal(nf, ref.ntris);
    for (k = 0; k < 3; k++) {
        assert_near(lo[k], ref.lo[k], 1e-7);
        assert_near(hi[k], ref.hi[k], 1e-7);
    }
    free(text);
    tool_mesh_free(&mesh);
}

/* A second, independent reader: the core's OBJ parser (src/mesh.c). */
static void obj_reads_back_with_the_core_mesh_reader(void **state)
{
    static ref_mesh ref;
    static fsp_real pos[NU * NW][3];
    static uint32_t tri[2 * (NU - 1) * (NW - 1)][3];
    fsp_mask m;
    tool_mesh mesh;
    fsp_mesh rd;
    fsp_diag d;
    char *text;
    size_t len;
    int i, k;
    (void)state;
    cylinder_mask(&m);
    reference(&ref, &m);
    assert_int_equal(tool_mesh_build_trims(&mesh, &m, NU, NW, 0), 0);
    text = capture(&len, 0, &mesh, NULL);
    memset(&rd, 0, sizeof rd);
    assert_ok(fsp_mesh_read_obj(&rd, text, len, &d), &d);
    assert_int_equal(rd.nvertices, NU * NW);
    assert_int_equal(rd.ntriangles, ref.ntris);
    rd.positions = pos;
    rd.triangles = tri;
    rd.max_vertices = NU * NW;
    rd.max_triangles = 2 * (NU - 1) * (NW - 1);
    assert_ok(fsp_mesh_read_obj(&rd, text, len, &d), &d);
    for (i = 0; i < NU * NW; i++)
        for (k = 0; k < 3; k++)
            assert_near(pos[i][k], ref.pos[3 * i + k], 1e-7);
    for (i = 0; i < ref.ntris; i++)
        for (k = 0; k < 3; k++)
            assert_int_equal(tri[i][k], ref.idx[3 * i + k]);
    free(text);
    tool_mesh_free(&mesh);
}

static float le_float(const unsigned char *p)
{
    uint32_t v = (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
    float f;
    memcpy(&f, &v, 4);
    return f;
}

static uint32_t le_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static void ply_reread_gives_the_tessellation(void **state)
{
    static ref_mesh ref;
    fsp_mask m;
    tool_mesh mesh;
    char *data, *end;
    size_t len;
    int nv = -1, nf = -1, nprops = 0, i, k;
    const unsigned char *p;
    (void)state;
    cylinder_mask(&m);
    reference(&ref, &m);
    assert_int_equal(tool_mesh_build_trims(&mesh, &m, NU, NW, 0), 0);
    data = capture(&len, 1, &mesh, NULL);
    assert_memory_equal(data, "ply\nformat binary_little_endian 1.0\n", 36);
    end = strstr(data, "end_header\n");
    assert_non_null(end);
    {
        char *h = data;
        while (h < end) {
            if (sscanf(h, "element vertex %d", &nv) == 1 || sscanf(h, "element face %d", &nf) == 1)
                ;
            else if (!strncmp(h, "property float", 14))
                nprops++;
            h = strchr(h, '\n') + 1;
        }
    }
    assert_int_equal(nv, NU * NW);
    assert_int_equal(nf, ref.ntris);
    assert_int_equal(nprops, 8);
    p = (const unsigned char *)end + strlen("end_header\n");
    assert_int_equal((size_t)(p - (const unsigned char *)data) + (size_t)nv * 32 + (size_t)nf * 13, len);
    for (i = 0; i < nv; i++, p += 32)
        for (k = 0; k < 3; k++)
            assert_near(le_float(p + 4 * k), ref.pos[3 * i + k], 0);
    {   /* and the core's PLY reader (src/mesh.c) agrees */
        static fsp_real pos[NU * NW][3];
        static uint32_t tri[2 * (NU - 1) * (NW - 1)][3];
        fsp_mesh rd;
        fsp_diag d;
        memset(&rd, 0, sizeof rd);
        assert_ok(fsp_mesh_read_ply(&rd, data, len, &d), &d);
        assert_int_equal(rd.nvertices, NU * NW);
        assert_int_equal(rd.ntriangles, ref.ntris);
        rd.positions = pos;
        rd.triangles = tri;
        rd.max_vertices = NU * NW;
        rd.max_triangles = 2 * (NU - 1) * (NW - 1);
        assert_ok(fsp_mesh_read_ply(&rd, data, len, &d), &d);
        for (i = 0; i < nv; i++)
            for (k = 0; k < 3; k++)
                assert_near(pos[i][k], ref.pos[3 * i + k], 0);
        for (i = 0; i < nf; i++)
            for (k = 0; k < 3; k++)
                assert_int_equal(tri[i][k], ref.idx[3 * i + k]);
    }
    for (i = 0; i < nf; i++, p += 13) {
        assert_int_equal(p[0], 3);
        for (k = 0; k < 3; k++)
            assert_int_equal(le_u32(p + 1 + 4 * k), ref.idx[3 * i + k]);
    }
    free(data);
    tool_mesh_free(&mesh);
}

static void glb_container_is_well_formed(void **state)
{
    fsp_mask m;
    tool_mesh mesh;
    tool_gltf_desc d;
    unsigned char *b;
    size_t len, jlen, blen;
    char want[64];
    (void)state;
    cylinder_mask(&m);
    assert_int_equal(tool_mesh_build_trims(&mesh, &m, NU, NW, 0), 0);
    memset(&d, 0, sizeof d);
    d.binary = 1;
    b = (unsigned char *)capture(&len, 2, &mesh, &d);
    assert_memory_equal(b, "glTF", 4);
    assert_int_equal(le_u32(b + 4), 2);
    assert_int_equal(le_u32(b + 8), len);
    jlen = le_u32(b + 12);
    assert_memory_equal(b + 16, "JSON", 4);
    assert_int_equal(jlen % 4, 0);
    assert_int_equal(b[20], '{');
    blen = le_u32(b + 20 + jlen);
    assert_memory_equal(b + 24 + jlen, "BIN\0", 4);
    assert_int_equal(blen % 4, 0);
    assert_int_equal(28 + jlen + blen, len);
    /* at least the indices, positions, normals and texture coordinates */
    assert_true(blen >= (size_t)(12 * mesh.ntris + 32 * mesh.nverts));
    snprintf(want, sizeof want, "\"count\":%d,\"type\":\"VEC3\"", NU * NW);
    b[20 + jlen - 1] = '\0';
    assert_non_null(strstr((char *)b + 20, want));
    free(b);
    tool_mesh_free(&mesh);
}

/* The morph target of an AU is the tessellated control-point displacement; a second method
 * is to pose the mask and subtract the tessellations. */
static void morph_targets_equal_posed_minus_neutral(void **state)
{
    static ref_mesh neutral, posed;
    static fsp_au_table table;
    static tool_morphs mo;
    static fsp_mask m, p;
    tool_mesh mesh;
    int a, i, pass;
    (void)state;
    assert_ok(fsp_au_table_default(&table), NULL);
    for (pass = 0; pass < 2; pass++) {
    cylinder_mask(&m);
    if (pass) { /* a refined mask: its overlays ride along, the morphs hold their move */
        test_rng rng = { 5 };
        int k, rect[4];
        for (k = 0; k < 2; k++) {
            assert_true(fsp_refine_region_rect(k ? "eyes" : "mouth", 1, rect));
            assert_ok(fsp_refine_add(&m, k ? "eyes" : "mouth", 1, rect, NULL), NULL);
        }
        for (k = 0; k < 3 * fsp_refine_cp_count(&m); k++)
            m.ocp[k / 3][k % 3] = test_rng_uniform(&rng, -0.05, 0.05);
    }
    reference(&neutral, &m);
    assert_int_equal(tool_mesh_build_trims(&mesh, &m, NU, NW, 0), 0);
    assert_int_equal(tool_morphs_build(&mo, &mesh, &m, &table, NULL, 0), 0);
    assert_int_equal(mo.n, table.nau);
    for (a = 0; a < table.nau; a++) {
        fsp_au_weights w;
        char name[48];
        double moved = 0;
        fsp_au_weights_clear(&w);
        w.w[a] = 1;
        assert_ok(fsp_facs_pose(&p, &m, &table, &w), NULL);
        reference(&posed, &p);
        for (i = 0; i < 3 * NU * NW; i++) {
            assert_near(mo.deltas[a][i], posed.pos[i] - neutral.pos[i], 1e-6);
            moved += fabs(mo.deltas[a][i]);
        }
        assert_true(moved > 0);
        /* the posed normals are the base ones plus the normal deltas: unit vectors */
        for (i = 0; i < NU * NW; i++) {
            double n2 = 0;
            int k;
            for (k = 0; k < 3; k++) {
                double n = mesh.normals[3 * i + k] + mo.ndeltas[a][3 * i + k];
                n2 += n * n;
            }
            assert_near(n2, 1.0, 1e-5);
        }
        snprintf(name, sizeof name, "AU%s", table.au[a].id);
        assert_string_equal(mo.names[a], name);
    }
    tool_morphs_free(&mo);
    assert_int_equal(tool_morphs_build(&mo, &mesh, &m, &table, NULL, 1), 0);
    assert_string_equal(mo.names[fsp_au_find(&table, "12L")], "mouthSmileLeft");
    assert_string_equal(mo.names[fsp_au_find(&table, "23")], "AU23");
    tool_morphs_free(&mo);
    tool_mesh_free(&mesh);
    }
}

static void arkit_names_follow_the_documented_table(void **state)
{
    static const char *const pairs[][2] = {
        { "1", "browInnerUp" },          { "2L", "browOuterUpLeft" }, { "2R", "browOuterUpRight" },
        { "4L", "browDownLeft" },        { "4R", "browDownRight" },   { "12L", "mouthSmileLeft" },
        { "12R", "mouthSmileRight" },    { "15L", "mouthFrownLeft" }, { "15R", "mouthFrownRight" },
        { "26", "jawOpen" },             { "45L", "eyeBlinkLeft" },   { "45R", "eyeBlinkRight" },
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof pairs / sizeof pairs[0]; i++) {
        const char *n = fsp_au_arkit_name(pairs[i][0]);
        assert_non_null(n);
        assert_string_equal(n, pairs[i][1]);
    }
    assert_null(fsp_au_arkit_name("23"));
    assert_null(fsp_au_arkit_name("12"));
}

/* ---- the holes cut along the trim curves ---- */

typedef struct uedge {
    uint32_t a, b;
} uedge;

static int uedge_cmp(const void *x, const void *y)
{
    const uedge *p = x, *q = y;
    if (p->a != q->a)
        return p->a < q->a ? -1 : 1;
    return p->b < q->b ? -1 : p->b > q->b;
}

static double seg_dist(double pu, double pw, const double a[2], const double b[2])
{
    double du = b[0] - a[0], dw = b[1] - a[1], t = ((pu - a[0]) * du + (pw - a[1]) * dw) / (du * du + dw * dw);
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    du = a[0] + t * du - pu;
    dw = a[1] + t * dw - pw;
    return sqrt(du * du + dw * dw);
}

/* The (u, w) distance from (u, w) to trim t's outline. */
static double outline_dist(const fsp_trim *t, double u, double w)
{
    double best = HUGE_VAL;
    int q;
    for (q = 0; q < t->n; q++) {
        double a[2] = { t->uw[q][0], t->uw[q][1] };
        double b[2] = { t->uw[(q + 1) % t->n][0], t->uw[(q + 1) % t->n][1] };
        double d = seg_dist(u, w, a, b);
        best = d < best ? d : best;
    }
    return best;
}

/* The hole outline of a mesh (positions, params, triangles): the edges one triangle uses
 * away from the domain's border. Returns the share of its vertices whose outline turns by
 * more than 45 degrees in 3-D; *on_curve gets the largest (u, w) distance of an outline
 * vertex from the trim polygons, *nverts their number. */
static double outline_sharp_share(const fsp_mask *mask, const float *pos, const float *par,
                                  int nv, const uint32_t *idx, int ntris, double *on_curve,
                                  int *nverts)
{
    uedge *e = malloc(sizeof(uedge) * 3 * (size_t)ntris);
    int *nb = malloc(sizeof(int) * 2 * (size_t)nv), *deg = calloc((size_t)nv, sizeof(int));
    int i, k, ne = 0, sharp = 0, count = 0;
    assert_non_null(e);
    assert_non_null(nb);
    assert_non_null(deg);
    for (i = 0; i < ntris; i++)
        for (k = 0; k < 3; k++) {
            uint32_t a = idx[3 * i + k], b = idx[3 * i + (k + 1) % 3];
            e[ne].a = a < b ? a : b;
            e[ne++].b = a < b ? b : a;
        }
    qsort(e, (size_t)ne, sizeof *e, uedge_cmp);
    *on_curve = 0;
    for (i = 0; i < ne;) {
        int j = i;
        while (j < ne && e[j].a == e[i].a && e[j].b == e[i].b)
            j++;
        if (j - i == 1) {
            uint32_t v[2] = { e[i].a, e[i].b };
            int interior = 1;
            for (k = 0; k < 2; k++) {
                double u = par[2 * v[k]], w = par[2 * v[k] + 1];
                if (u < 1e-6 || u > 10 - 1e-6 || w < 1e-6 || w > 13 - 1e-6)
                    interior = 0;
            }
            if (interior)
                for (k = 0; k < 2; k++) {
                    assert_true(deg[v[k]] < 2); /* a vertex of the outline has two outline edges */
                    nb[2 * (int)v[k] + deg[v[k]]++] = (int)v[1 - k];
                }
        }
        i = j;
    }
    for (i = 0; i < nv; i++) {
        double d1[3], d2[3], c, l1 = 0, l2 = 0, best = 1e30;
        int t;
        if (!deg[i])
            continue;
        assert_int_equal(deg[i], 2);
        for (k = 0; k < 3; k++) {
            d1[k] = pos[3 * i + k] - pos[3 * nb[2 * i] + k];
            d2[k] = pos[3 * nb[2 * i + 1] + k] - pos[3 * i + k];
            l1 += d1[k] * d1[k];
            l2 += d2[k] * d2[k];
        }
        /* the turn: the angle between the edges followed through the vertex (the same
         * whichever neighbour comes first) */
        c = (d1[0] * d2[0] + d1[1] * d2[1] + d1[2] * d2[2]) / sqrt(l1 * l2);
        if (c < 0.70710678118654752)
            sharp++;
        count++;
        for (t = 0; t < mask->ntrims; t++) {
            const fsp_trim *tr = &mask->trims[t];
            int q;
            for (q = 0; q < tr->n; q++) {
                double a[2] = { tr->uw[q][0], tr->uw[q][1] };
                double b[2] = { tr->uw[(q + 1) % tr->n][0], tr->uw[(q + 1) % tr->n][1] };
                double dd = seg_dist(par[2 * i], par[2 * i + 1], a, b);
                best = dd < best ? dd : best;
            }
        }
        *on_curve = best > *on_curve ? best : *on_curve;
    }
    *nverts = count;
    free(e);
    free(nb);
    free(deg);
    return count ? (double)sharp / count : 0.0;
}

/* Checks one export of m at nu x nw against the trim curves; returns the share of the
 * outline's vertices turning by more than 45 degrees. */
static double check_holes_at(const fsp_mask *m, int nu, int nw, double hole_area, int verbose)
{
    tool_mesh mesh;
    double on_curve, share, area = 0;
    int n, i, k;
    assert_int_equal(tool_mesh_build(&mesh, m, nu, nw), 0);
    /* every crossed triangle cut exactly, none the simple way */
    if (mesh.fallbacks)
        print_message("%d x %d: %d triangles cut the simple way\n", nu, nw, mesh.fallbacks);
    assert_int_equal(mesh.fallbacks, 0);
    share = outline_sharp_share(m, mesh.positions, mesh.params, mesh.nverts, mesh.indices,
                                mesh.ntris, &on_curve, &n);
    if (verbose)
        print_message("%d x %d: %d outline vertices, %.1f %% turn > 45 deg, %.2g off the curve\n",
                      nu, nw, n, 100 * share, on_curve);
    assert_true(n >= 3 * m->ntrims);
    assert_true(on_curve < 1e-5);
    for (i = 0; i < mesh.ntris; i++) {
        const uint32_t *t = mesh.indices + 3 * i;
        const float *a = mesh.params + 2 * t[0], *b = mesh.params + 2 * t[1], *c = mesh.params + 2 * t[2];
        double u = ((double)a[0] + b[0] + c[0]) / 3, w = ((double)a[1] + b[1] + c[1]) / 3;
        area += fabs(((double)b[0] - a[0]) * ((double)c[1] - a[1]) - ((double)b[1] - a[1]) * ((double)c[0] - a[0])) / 2;
        /* nothing kept inside a hole (a sliver's centroid may sit on the curve: a tiny one,
         * or a long thin one along a segment of the outline where the outline runs almost
         * along a grid line, as a lid's does, within the outline vertices' own 1e-5) */
        k = fsp_mask_trim_at(m, u, w);
        assert_true(k < 0 ||
                    fabs(((double)b[0] - a[0]) * ((double)c[1] - a[1]) - ((double)b[1] - a[1]) * ((double)c[0] - a[0])) < 1e-9 ||
                    outline_dist(&m->trims[k], u, w) < 1e-5);
    }
    /* the triangles cover the domain less the trim polygons' areas (the shoelace formula),
     * each once */
    assert_near(area, 10.0 * 13.0 - hole_area, 2e-5);
    tool_mesh_free(&mesh);
    return share;
}

/* The share at every resolution up to 40 x 40 (where a hole is a few cells or less) and
 * a sample of the rest of export's range 2..1024, odd shapes included; the worst. */
static double sweep_holes(const fsp_mask *m, const char *name)
{
    static const int res[][2] = { { 61, 79 }, { 90, 120 }, { 121, 157 }, { 241, 313 }, { 400, 100 },
                                  { 2, 1024 }, { 1024, 2 }, { 17, 1000 }, { 997, 31 }, { 512, 663 },
                                  { 1024, 1024 } };
    double hole_area = 0, worst = 0, share;
    size_t r;
    int nu, nw, k, wu = 0, ww = 0;
    for (k = 0; k < m->ntrims; k++) {
        const fsp_trim *tr = &m->trims[k];
        double a = 0;
        int q;
        for (q = 0; q < tr->n; q++) {
            a += tr->uw[q][0] * tr->uw[(q + 1) % tr->n][1] - tr->uw[(q + 1) % tr->n][0] * tr->uw[q][1];
            assert_true(tr->uw[q][0] > 0 && tr->uw[q][0] < 10 && tr->uw[q][1] > 0 && tr->uw[q][1] < 13);
        }
        hole_area += fabs(a) / 2;
    }
    /* under the sanitizers every third (their pass checks the code, not the figures) */
    for (nu = 2; nu <= 40; nu += getenv("FSP_SANITIZED") ? 3 : 1)
        for (nw = 2; nw <= 40; nw += getenv("FSP_SANITIZED") ? 3 : 1) {
            share = check_holes_at(m, nu, nw, hole_area, nu == 11 && nw == 14);
            if (share > worst) {
                worst = share;
                wu = nu;
                ww = nw;
            }
        }
    for (r = 0; r < sizeof res / sizeof res[0]; r++) {
        if (getenv("FSP_SANITIZED") && res[r][0] * res[r][1] > 300000) {
            print_message("%d x %d: skipped, slow under the sanitizers\n", res[r][0], res[r][1]);
            continue;
        }
        share = check_holes_at(m, res[r][0], res[r][1], hole_area, 1);
        if (share > worst) {
            worst = share;
            wu = res[r][0];
            ww = res[r][1];
        }
    }
    print_message("%s: worst %.1f %% turn > 45 deg, at %d x %d\n", name, 100 * worst, wu, ww);
    return worst;
}

/* Trims of any shape: star-shaped polygons (simple, each its own hole) of random radii
 * around random centres, a few to a mask, cut exactly at every resolution up to 24 x 24
 * (area, outline on the curves, no fallback); then self-crossing scribbles, which may
 * fall back but must give a well-formed mesh. */
static void holes_of_any_simple_trim_are_cut_exactly(void **state)
{
    static fsp_mask m;
    test_rng rng = { 2024 };
    int trial, nu, nw, k, q, i;
    (void)state;
    for (trial = 0; trial < 12; trial++) {
        double hole_area = 0;
        assert_int_equal(tool_synth_mask(&m), 0);
        m.ntrims = 1 + trial % 3;
        for (k = 0; k < m.ntrims; k++) {
            fsp_trim *t = &m.trims[k];
            /* centres in their own third of the domain, so the trims never overlap */
            double cu = 1.7 + 3.2 * k + test_rng_uniform(&rng, 0, 0.6), cw = test_rng_uniform(&rng, 3, 10);
            double r0 = test_rng_uniform(&rng, 0.05, 1.2), a = 0;
            t->n = 3 + (int)test_rng_uniform(&rng, 0, 60);
            snprintf(t->name, sizeof t->name, "t%d", k);
            for (q = 0; q < t->n; q++) {
                double ang = 6.283185307179586 * q / t->n * (trial % 2 ? -1 : 1), r = r0 * test_rng_uniform(&rng, 0.3, 1.0);
                t->uw[q][0] = cu + r * cos(ang);
                t->uw[q][1] = cw + 1.3 * r * sin(ang);
            }
            for (q = 0; q < t->n; q++)
                a += t->uw[q][0] * t->uw[(q + 1) % t->n][1] - t->uw[(q + 1) % t->n][0] * t->uw[q][1];
            hole_area += fabs(a) / 2;
        }
        for (nu = 2; nu <= 24; nu += 1 + trial % 2)
            for (nw = 2; nw <= 24; nw += 1 + (trial + 1) % 2) {
                tool_mesh mesh;
                double on_curve, area = 0;
                int n;
                assert_int_equal(tool_mesh_build(&mesh, &m, nu, nw), 0);
                assert_int_equal(mesh.fallbacks, 0);
                (void)outline_sharp_share(&m, mesh.positions, mesh.params, mesh.nverts, mesh.indices,
                                          mesh.ntris, &on_curve, &n);
                assert_true(on_curve < 1e-5);
                for (i = 0; i < mesh.ntris; i++) {
                    const float *p0 = mesh.params + 2 * mesh.indices[3 * i], *p1 = mesh.params + 2 * mesh.indices[3 * i + 1],
                                *p2 = mesh.params + 2 * mesh.indices[3 * i + 2];
                    area += fabs(((double)p1[0] - p0[0]) * ((double)p2[1] - p0[1]) -
                                 ((double)p1[1] - p0[1]) * ((double)p2[0] - p0[0])) / 2;
                }
                assert_near(area, 130.0 - hole_area, 2e-5);
                tool_mesh_free(&mesh);
            }
    }
    for (trial = 0; trial < 6; trial++) { /* scribbles: any points, the polygon crossing itself */
        assert_int_equal(tool_synth_mask(&m), 0);
        m.ntrims = 2;
        for (k = 0; k < 2; k++) {
            m.trims[k].n = 3 + (int)test_rng_uniform(&rng, 0, 40);
            for (q = 0; q < m.trims[k].n; q++) {
                m.trims[k].uw[q][0] = test_rng_uniform(&rng, 0.2, 9.8);
                m.trims[k].uw[q][1] = test_rng_uniform(&rng, 0.2, 12.8);
            }
        }
        for (nu = 2; nu <= 32; nu += 5) {
            tool_mesh mesh;
            assert_int_equal(tool_mesh_build(&mesh, &m, nu, nu + 3), 0);
            for (i = 0; i < 3 * mesh.ntris; i++)
                assert_true(mesh.indices[i] < (uint32_t)mesh.nverts);
            tool_mesh_free(&mesh);
        }
    }
}

static void hole_outlines_follow_the_trim_curves_at_every_resolution(void **state)
{
    static fsp_mask face, refined;
    int k;
    (void)state;
    assert_int_equal(tool_synth_mask(&face), 0);
    refined = face;
    {   /* and on a refined mask: the shipped regions with small random offsets */
        test_rng rng = { 77 };
        int level, i, e, rect[4];
        for (level = 1; level <= 2; level++)
            for (k = 0; k < 2; k++) {
                assert_true(fsp_refine_region_rect(k ? "eyes" : "mouth", level, rect));
                assert_ok(fsp_refine_add(&refined, k ? "eyes" : "mouth", level, rect, NULL), NULL);
            }
        for (i = 0; i < fsp_refine_cp_count(&refined); i++)
            for (e = 0; e < 3; e++)
                refined.ocp[i][e] = test_rng_uniform(&rng, -0.002, 0.002);
    }
    assert_true(sweep_holes(&face, "synthetic face") <= 0.05);
    assert_true(sweep_holes(&refined, "synthetic face refined") <= 0.05);
    {   /* the measure sees the steps of whole cells left out */
        static float pos[61 * 79 * 3], par[61 * 79 * 2];
        static uint32_t idx[6 * 60 * 78];
        fsp_tess t;
        double on_curve, share;
        int n, tris;
        memset(&t, 0, sizeof t);
        t.nu = 61;
        t.nw = 79;
        t.skip_trimmed = 1;
        t.positions = pos;
        t.params = par;
        t.indices = idx;
        tris = fsp_mask_tessellate(&face, &t);
        share = outline_sharp_share(&face, pos, par, 61 * 79, idx, tris, &on_curve, &n);
        print_message("cells left out, 61 x 79: %.1f %% turn > 45 deg\n", 100 * share);
        assert_true(share > 0.25);
    }
}

/* How far triangles (positions, params, idx) are from the surface they stand for: at the
 * centroid and the edge midpoints of every triangle, the distance from the linear
 * interpolation of the vertices to fsp_mask_eval there; max and rms over the samples in
 * the overlays' rectangles of `regions` (in[]) and over the rest (out[]). */
static void chord_deviation_of(const fsp_mask *m, const fsp_mask *regions, const float *pos, const float *par,
                               const uint32_t *idx, int ntris, double in[2], double out[2])
{
    static const double bary[4][3] = { { 1.0 / 3, 1.0 / 3, 1.0 / 3 }, { 0.5, 0.5, 0 }, { 0, 0.5, 0.5 }, { 0.5, 0, 0.5 } };
    double sum[2] = { 0, 0 };
    long cnt[2] = { 0, 0 };
    int i, s, k, o;
    in[0] = out[0] = 0;
    for (i = 0; i < ntris; i++) {
        const uint32_t *t = idx + 3 * i;
        for (s = 0; s < 4; s++) {
            double u = 0, w = 0, lin[3] = { 0, 0, 0 }, d2 = 0;
            fsp_real pt[FSP_MASK_DIM];
            int inside = 0;
            for (k = 0; k < 3; k++) {
                u += bary[s][k] * par[2 * t[k]];
                w += bary[s][k] * par[2 * t[k] + 1];
                for (o = 0; o < 3; o++)
                    lin[o] += bary[s][k] * pos[3 * (size_t)t[k] + (size_t)o];
            }
            fsp_mask_eval(m, u, w, pt, NULL, NULL);
            for (o = 0; o < 3; o++)
                d2 += (pt[o] - lin[o]) * (pt[o] - lin[o]);
            for (o = 0; o < regions->noverlays; o++)
                inside |= u >= regions->overlays[o].u0 && u <= regions->overlays[o].u1 &&
                          w >= regions->overlays[o].w0 && w <= regions->overlays[o].w1;
            sum[inside] += d2;
            cnt[inside]++;
            if (inside)
                in[0] = sqrt(d2) > in[0] ? sqrt(d2) : in[0];
            else
                out[0] = sqrt(d2) > out[0] ? sqrt(d2) : out[0];
        }
    }
    out[1] = cnt[0] ? sqrt(sum[0] / (double)cnt[0]) : 0;
    in[1] = cnt[1] ? sqrt(sum[1] / (double)cnt[1]) : 0;
}

/* The same for the export of m (no holes) at nu x nw. */
static void chord_deviation(const fsp_mask *m, const fsp_mask *regions, int nu, int nw, double in[2], double out[2])
{
    tool_mesh mesh;
    assert_int_equal(tool_mesh_build_trims(&mesh, m, nu, nw, 0), 0);
    chord_deviation_of(m, regions, mesh.positions, mesh.params, mesh.indices, mesh.ntris, in, out);
    tool_mesh_free(&mesh);
}

/* The same for the uniform grid (fsp_mask_tessellate), no holes. */
static void chord_deviation_uniform(const fsp_mask *m, int nu, int nw, double in[2], double out[2])
{
    float *pos = malloc(sizeof(float) * 3 * (size_t)(nu * nw)), *par = malloc(sizeof(float) * 2 * (size_t)(nu * nw));
    uint32_t *idx = malloc(sizeof(uint32_t) * 6 * (size_t)((nu - 1) * (nw - 1)));
    fsp_tess t;
    int tris;
    assert_non_null(pos);
    assert_non_null(par);
    assert_non_null(idx);
    memset(&t, 0, sizeof t);
    t.nu = nu;
    t.nw = nw;
    t.positions = pos;
    t.params = par;
    t.indices = idx;
    tris = fsp_mask_tessellate(m, &t);
    assert_int_equal(tris, 2 * (nu - 1) * (nw - 1));
    chord_deviation_of(m, m, pos, par, idx, tris, in, out);
    free(pos);
    free(par);
    free(idx);
}

/* A refined mask's export is finer over its overlays: there the cells are split in four,
 * so the chord error of a smooth surface falls about fourfold (second order in the
 * spacing), the rest stays the uniform grid's; the triangles still meet edge to edge. */
static void export_is_finer_where_the_overlays_are(void **state)
{
    static fsp_mask face, refined;
    test_rng rng = { 31 };
    tool_mesh mesh, plain;
    double in[2], out[2], uin[2], uout[2];
    int level, k, i, e, rect[4], ne = 0, border = 0;
    uedge *edges;
    (void)state;
    assert_int_equal(tool_synth_mask(&face), 0);
    refined = face;
    for (level = 1; level <= 2; level++)
        for (k = 0; k < 2; k++) {
            assert_true(fsp_refine_region_rect(k ? "eyes" : "mouth", level, rect));
            assert_ok(fsp_refine_add(&refined, k ? "eyes" : "mouth", level, rect, NULL), NULL);
        }
    for (i = 0; i < fsp_refine_cp_count(&refined); i++)
        for (e = 0; e < 3; e++)
            refined.ocp[i][e] = test_rng_uniform(&rng, -0.01, 0.01);
    /* a plain mask keeps the uniform grid */
    assert_int_equal(tool_mesh_build_trims(&plain, &face, 61, 79, 0), 0);
    assert_int_equal(plain.nverts, 61 * 79);
    assert_int_equal(plain.ntris, 2 * 60 * 78);
    tool_mesh_free(&plain);
    assert_int_equal(tool_mesh_build_trims(&mesh, &refined, 61, 79, 0), 0);
    assert_true(mesh.nverts > 61 * 79);
    /* edge to edge: every edge inside the domain is used by two triangles, once each way */
    edges = malloc(sizeof(uedge) * 3 * (size_t)mesh.ntris);
    assert_non_null(edges);
    for (i = 0; i < mesh.ntris; i++)
        for (k = 0; k < 3; k++) {
            uint32_t a = mesh.indices[3 * i + k], b = mesh.indices[3 * i + (k + 1) % 3];
            edges[ne].a = a < b ? a : b;
            edges[ne++].b = a < b ? b : a;
        }
    qsort(edges, (size_t)ne, sizeof *edges, uedge_cmp);
    for (i = 0; i < ne;) {
        int j = i;
        while (j < ne && edges[j].a == edges[i].a && edges[j].b == edges[i].b)
            j++;
        if (j - i == 1) {
            const float *pa = mesh.params + 2 * edges[i].a, *pb = mesh.params + 2 * edges[i].b;
            int on_border = (pa[0] == 0 && pb[0] == 0) || (pa[0] == 10 && pb[0] == 10) ||
                            (pa[1] == 0 && pb[1] == 0) || (pa[1] == 13 && pb[1] == 13);
            assert_true(on_border);
            border++;
        } else
            assert_int_equal(j - i, 2);
        i = j;
    }
    assert_int_equal(border, 2 * 60 + 2 * 78);
    free(edges);
    chord_deviation_of(&refined, &refined, mesh.positions, mesh.params, mesh.indices, mesh.ntris, in, out);
    chord_deviation_uniform(&refined, 61, 79, uin, uout);
    print_message("61 x 79: %d vertices (uniform %d); chord rms in the overlays %.3g (uniform %.3g), "
                  "elsewhere %.3g (uniform %.3g)\n", mesh.nverts, 61 * 79, in[1], uin[1], out[1], uout[1]);
    assert_true(in[1] < 0.35 * uin[1]);
    assert_true(in[0] < 0.5 * uin[0]);
    assert_true(out[1] < 1.05 * uout[1]);
    tool_mesh_free(&mesh);
}

/* Masks fitted to real heads, named on the command line: `test_export --holes MASK...`
 * (tests/cli_export_holes.sh fits the ICT head and Fran, plain and refined, and runs it). */
static char **hole_masks;

static void hole_outlines_follow_the_trim_curves_of_fitted_masks(void **state)
{
    static fsp_mask m;
    int i;
    (void)state;
    for (i = 0; hole_masks[i]; i++) {
        assert_int_equal(tool_load_mask(&m, hole_masks[i]), 0);
        assert_true(m.ntrims > 0);
        assert_true(sweep_holes(&m, hole_masks[i]) <= 0.05);
        {
            static const int res[][2] = { { 11, 14 }, { 31, 41 }, { 61, 79 }, { 121, 157 } };
            size_t r;
            for (r = 0; r < sizeof res / sizeof res[0]; r++) {
                double in[2], out[2], uin[2], uout[2];
                if (!m.noverlays)
                    break;
                chord_deviation(&m, &m, res[r][0], res[r][1], in, out);
                chord_deviation_uniform(&m, res[r][0], res[r][1], uin, uout);
                print_message("  chord %d x %d: in the overlays max %.3g rms %.3g (uniform grid: max %.3g rms %.3g); "
                              "elsewhere max %.3g rms %.3g (uniform: max %.3g rms %.3g)\n", res[r][0], res[r][1],
                              in[0], in[1], uin[0], uin[1], out[0], out[1], uout[0], uout[1]);
            }
        }
    }
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(obj_reread_gives_the_tessellation),
        cmocka_unit_test(obj_reads_back_with_the_core_mesh_reader),
        cmocka_unit_test(ply_reread_gives_the_tessellation),
        cmocka_unit_test(glb_container_is_well_formed),
        cmocka_unit_test(morph_targets_equal_posed_minus_neutral),
        cmocka_unit_test(arkit_names_follow_the_documented_table),
        cmocka_unit_test(hole_outlines_follow_the_trim_curves_at_every_resolution),
        cmocka_unit_test(export_is_finer_where_the_overlays_are),
        cmocka_unit_test(holes_of_any_simple_trim_are_cut_exactly),
    };
    const struct CMUnitTest fitted[] = {
        cmocka_unit_test(hole_outlines_follow_the_trim_curves_of_fitted_masks),
    };
    if (argc > 2 && !strcmp(argv[1], "--holes")) {
        hole_masks = argv + 2;
        return cmocka_run_group_tests(fitted, NULL, NULL);
    }
    return cmocka_run_group_tests(tests, NULL, NULL);
}
