/* src/mesh.c — OBJ, VTK legacy and PLY readers over caller buffers (the virtual scanner
 * that turns a mesh into a range grid is src/scanner.c). */
#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "facespline/mesh.h"
#include "text_int.h"

/* ---- shared ---- */

static int word_is(const char *w, size_t n, const char *s)
{
    return n == strlen(s) && memcmp(w, s, n) == 0;
}

/* The mesh being read: counts always, values only when `store`. */
typedef struct reader {
    fsp_mesh *m;
    int store;
    int nv, nt, nvt, has_tc, has_col;
    int nf, ni; /* polygon faces and their indices */
} reader;

/* Records one corner of the face being read (face number rd->nf). */
static fsp_result add_corner(reader *rd, fspi_text *t, int line, long v, fsp_diag *diag)
{
    fsp_mesh *m = rd->m;
    if (rd->ni >= FSP_MESH_MAX_INDICES)
        return fspi_text_fail(t, diag, FSP_E_TOO_LARGE, "face", "more than %d face indices",
                             FSP_MESH_MAX_INDICES);
    if (rd->store && m->face_start && rd->ni < m->max_indices && rd->nf < m->max_faces) {
        m->face_vertices[rd->ni] = (int)v;
        if (m->face_line)
            m->face_line[rd->nf] = line;
    }
    rd->ni++;
    return FSP_OK;
}

/* Closes the face being read. */
static void end_face(reader *rd)
{
    fsp_mesh *m = rd->m;
    rd->nf++;
    if (rd->store && m->face_start && rd->nf <= m->max_faces) {
        m->face_start[0] = 0;
        m->face_start[rd->nf] = rd->ni;
    }
}

static fsp_result add_vertex(reader *rd, fspi_text *t, const fsp_real p[3], fsp_diag *diag)
{
    if (rd->nv >= FSP_MESH_MAX_VERTICES || (rd->store && rd->nv >= rd->m->max_vertices))
        return fspi_text_fail(t, diag, rd->store ? FSP_E_BUFFER : FSP_E_TOO_LARGE, "vertex",
                             "more than %d vertices", rd->store ? rd->m->max_vertices : FSP_MESH_MAX_VERTICES);
    if (rd->store)
        memcpy(rd->m->positions[rd->nv], p, sizeof(fsp_real) * 3);
    rd->nv++;
    return FSP_OK;
}

static fsp_result add_triangle(reader *rd, fspi_text *t, uint32_t a, uint32_t b, uint32_t c,
                               fsp_diag *diag)
{
    if (rd->nt >= FSP_MESH_MAX_TRIANGLES || (rd->store && rd->m->triangles && rd->nt >= rd->m->max_triangles))
        return fspi_text_fail(t, diag, rd->store ? FSP_E_BUFFER : FSP_E_TOO_LARGE, "face",
                             "more than %d triangles", rd->store ? rd->m->max_triangles : FSP_MESH_MAX_TRIANGLES);
    if (rd->store && rd->m->triangles) {
        rd->m->triangles[rd->nt][0] = a;
        rd->m->triangles[rd->nt][1] = b;
        rd->m->triangles[rd->nt][2] = c;
    }
    rd->nt++;
    return FSP_OK;
}

static void finish(reader *rd)
{
    rd->m->nvertices = rd->nv;
    rd->m->ntriangles = rd->nt;
    rd->m->nfaces = rd->nf;
    rd->m->nindices = rd->ni;
    rd->m->nvt = rd->nvt;
    rd->m->has_texcoords = rd->has_tc && (!rd->store || rd->m->texcoords);
    rd->m->has_colors = rd->has_col && (!rd->store || rd->m->colors);
}

/* Whether the counted mesh fits the caller's buffers. */
static int fits(const fsp_mesh *m, const reader *rd)
{
    return rd->nv <= m->max_vertices && (!m->triangles || rd->nt <= m->max_triangles) &&
           (!m->face_start || (rd->nf <= m->max_faces && rd->ni <= m->max_indices)) &&
           (!m->vt || rd->nvt <= m->max_vt);
}

typedef fsp_result (*pass_fn)(reader *rd, const char *buf, size_t len, fsp_diag *diag);

/* Every reader: a pass that validates and counts, then, when the caller gave buffers
 * that fit, a pass that stores. A failing read leaves the mesh untouched. */
static fsp_result read_two_pass(fsp_mesh *mesh, const char *buf, size_t len, fsp_diag *diag,
                                pass_fn pass)
{
    reader rd;
    fsp_result r;
    assert(mesh && (buf || len == 0));
    memset(&rd, 0, sizeof rd);
    rd.m = mesh;
    if ((r = pass(&rd, buf, len, diag)) != FSP_OK)
        return r;
    if (mesh->positions) {
        if (!fits(mesh, &rd))
            return fspi_diag_fail(diag, FSP_E_BUFFER, 0, "mesh",
                                 "the mesh has %d vertices, %d triangles, %d faces and %d texture coordinates",
                                 rd.nv, rd.nt, rd.nf, rd.nvt);
        memset(&rd, 0, sizeof rd);
        rd.m = mesh;
        rd.store = 1;
        if ((r = pass(&rd, buf, len, diag)) != FSP_OK)
            return r;
    }
    finish(&rd);
    return FSP_OK;
}

/* ---- OBJ ---- */

/* Parses one face corner "A", "A/T", "A//N", "A/T/N" into 0-based v and vt (-1: none). */
static fsp_result obj_corner(fspi_text *t, const char *w, size_t n, int nv, int nvt, long *v,
                             long *vt, fsp_diag *diag)
{
    long idx[3] = { 0, 0, 0 };
    int have[3] = { 0, 0, 0 }, part = 0;
    size_t i = 0;
    while (i <= n && part < 3) {
        long x = 0;
        int neg = 0, digits = 0;
        if (i < n && w[i] == '-') {
            neg = 1;
            i++;
        }
        while (i < n && w[i] >= '0' && w[i] <= '9') {
            if (x > 100000000L)
                return fspi_text_fail(t, diag, FSP_E_RANGE, "face",
                                     neg ? "face index '%s' counts back to before the first vertex"
                                         : "face index '%s' is too large",
                                     t->word);
            x = x * 10 + (w[i] - '0');
            i++;
            digits++;
        }
        if (digits) {
            idx[part] = neg ? -x : x;
            have[part] = 1;
        } else if (neg || part == 0) {
            return fspi_text_fail(t, diag, FSP_E_SYNTAX, "face", "bad face corner '%s'", t->word);
        }
        if (i == n)
            break;
        if (w[i] != '/')
            return fspi_text_fail(t, diag, FSP_E_SYNTAX, "face", "bad face corner '%s'", t->word);
        i++;
        part++;
    }
    if (i != n || part > 2)
        return fspi_text_fail(t, diag, FSP_E_SYNTAX, "face", "bad face corner '%s'", t->word);
    *v = idx[0] > 0 ? idx[0] - 1 : nv + idx[0];
    if (idx[0] == 0 || *v < 0 || *v >= nv)
        return fspi_text_fail(t, diag, FSP_E_RANGE, "face",
                             "vertex index %ld is outside 1..%d", idx[0], nv);
    *vt = -1;
    if (have[1]) {
        *vt = idx[1] > 0 ? idx[1] - 1 : nvt + idx[1];
        if (idx[1] == 0 || *vt < 0 || *vt >= nvt)
            return fspi_text_fail(t, diag, FSP_E_RANGE, "face",
                                 "texture index %ld is outside 1..%d", idx[1], nvt);
    }
    return FSP_OK;
}

static fsp_result obj_pass(reader *rd, const char *buf, size_t len, fsp_diag *diag)
{
    fspi_text t;
    fsp_result r;
    fspi_text_init(&t, buf, len);
    while (fspi_text_next_line(&t)) {
        const char *w;
        size_t n;
        fspi_text_word(&t, &w, &n);
        if (word_is(w, n, "v")) {
            fsp_real p[6];
            int k = 0, c;
            while (k < 6 && !fspi_text_line_done(&t))
                if ((r = fspi_text_real(&t, &p[k++], "v", diag)) != FSP_OK)
                    return r;
            if ((r = fspi_text_line_end(&t, "v", diag)) != FSP_OK)
                return r;
            if (k != 3 && k != 4 && k != 6)
                return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "v",
                                     "expected x y z [w] or x y z r g b, got %d values", k);
            for (c = 0; c < 3; c++)
                if (!(fabs(p[c]) < FSP_MESH_MAX_COORD))
                    return fspi_text_fail(&t, diag, FSP_E_RANGE, "v",
                                         "coordinate %g is beyond the scanner's range (|x| < %g)", p[c],
                                         FSP_MESH_MAX_COORD);
            if (k == 6) {
                for (c = 3; c < 6; c++)
                    if (p[c] < 0 || p[c] > 1)
                        return fspi_text_fail(&t, diag, FSP_E_RANGE, "v",
                                             "colour %g is outside 0..1", p[c]);
                if (rd->nv > 0 && !rd->has_col)
                    return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "v",
                                         "a colour where earlier vertices have none");
                rd->has_col = 1;
                if (rd->store && rd->m->colors && rd->nv < rd->m->max_vertices) {
                    rd->m->colors[rd->nv][0] = (float)p[3];
                    rd->m->colors[rd->nv][1] = (float)p[4];
                    rd->m->colors[rd->nv][2] = (float)p[5];
                }
            } else if (rd->has_col) {
                return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "v",
                                     "no colour where earlier vertices have one");
            }
            if (rd->store && rd->m->texcoords && rd->nv < rd->m->max_vertices)
                rd->m->texcoords[rd->nv][0] = rd->m->texcoords[rd->nv][1] = 0;
            if ((r = add_vertex(rd, &t, p, diag)) != FSP_OK)
                return r;
        } else if (word_is(w, n, "vt")) {
            fsp_real p[3] = { 0, 0, 0 };
            int k = 0;
            while (k < 3 && !fspi_text_line_done(&t))
                if ((r = fspi_text_real(&t, &p[k++], "vt", diag)) != FSP_OK)
                    return r;
            if (k == 0)
                return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "vt", "expected u [v [w]]");
            if ((r = fspi_text_line_end(&t, "vt", diag)) != FSP_OK)
                return r;
            if (rd->nvt >= FSP_MESH_MAX_VERTICES ||
                (rd->store && rd->m->vt && rd->nvt >= rd->m->max_vt))
                return fspi_text_fail(&t, diag, FSP_E_TOO_LARGE, "vt", "too many texture coordinates");
            if (rd->store && rd->m->vt) {
                rd->m->vt[rd->nvt][0] = p[0];
                rd->m->vt[rd->nvt][1] = p[1];
            }
            rd->nvt++;
        } else if (word_is(w, n, "f")) {
            long first = -1, prev = -1, v = -1, vt = -1;
            int corners = 0;
            while (fspi_text_word(&t, &w, &n)) {
                if ((r = obj_corner(&t, w, n, rd->nv, rd->nvt, &v, &vt, diag)) != FSP_OK)
                    return r;
                if (vt >= 0) {
                    rd->has_tc = 1;
                    if (rd->store && rd->m->texcoords && rd->m->vt)
                        memcpy(rd->m->texcoords[v], rd->m->vt[vt], sizeof(fsp_real) * 2);
                }
                if (corners == 0)
                    first = v;
                else if (corners >= 2 &&
                         (r = add_triangle(rd, &t, (uint32_t)first, (uint32_t)prev, (uint32_t)v, diag)) != FSP_OK)
                    return r;
                if ((r = add_corner(rd, &t, t.line, v, diag)) != FSP_OK)
                    return r;
                prev = v;
                corners++;
            }
            if (corners < 3)
                return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "face",
                                     "f: a face needs at least 3 corners, got %d", corners);
            end_face(rd);
        } else if (word_is(w, n, "vn") || word_is(w, n, "vp") || word_is(w, n, "o") ||
                   word_is(w, n, "g") || word_is(w, n, "s") || word_is(w, n, "usemtl") ||
                   word_is(w, n, "mtllib") || word_is(w, n, "l") || word_is(w, n, "p")) {
            continue;
        } else {
            t.lp = w;
            return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "statement", "unknown OBJ statement '%s'",
                                 t.word);
        }
    }
    if (rd->nv == 0 || rd->nt == 0)
        return fspi_diag_fail(diag, rd->nv ? FSP_E_MISSING : FSP_E_TRUNCATED, t.line,
                             rd->nv ? "face" : "v", "the file has no %s", rd->nv ? "face" : "vertex");
    return FSP_OK;
}

fsp_result fsp_mesh_read_obj(fsp_mesh *mesh, const char *buf, size_t len, fsp_diag *diag)
{
    return read_two_pass(mesh, buf, len, diag, obj_pass);
}

/* ---- OBJ materials and MTL ---- */

/* The rest of the current line as a name span of buf (quotes removed); 0 when empty. */
static int rest_name(fspi_text *t, const char *buf, fsp_text_span *s)
{
    const char *a = t->lp, *b = t->lend;
    while (a < b && (*a == ' ' || *a == '\t'))
        a++;
    if (b - a >= 2 && a[0] == '"' && b[-1] == '"') {
        a++;
        b--;
    }
    t->lp = t->lend;
    s->off = (size_t)(a - buf);
    s->len = (size_t)(b - a);
    s->line = t->line;
    return b > a;
}

fsp_result fsp_obj_read_materials(fsp_obj_materials *out, const char *buf, size_t len,
                                  fsp_diag *diag)
{
    fsp_obj_materials m;
    fspi_text t;
    int cur = -1, k;
    assert(out && (buf || !len));
    memset(&m, 0, sizeof m);
    m.most = -1;
    fspi_text_init(&t, buf, len);
    while (fspi_text_next_line(&t)) {
        const char *w;
        size_t n;
        fsp_text_span s;
        fspi_text_word(&t, &w, &n);
        if (word_is(w, n, "f")) {
            if (cur >= 0)
                m.faces[cur]++;
        } else if (word_is(w, n, "mtllib")) {
            if (!rest_name(&t, buf, &s))
                return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "mtllib", "expected a file name");
            if (m.nlibs < FSP_OBJ_MAX_LIBS)
                m.lib[m.nlibs] = s;
            m.nlibs++;
        } else if (word_is(w, n, "usemtl")) {
            if (!rest_name(&t, buf, &s))
                return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "usemtl", "expected a material name");
            cur = -1;
            for (k = 0; k < m.nmaterials && k < FSP_OBJ_MAX_MATERIALS; k++)
                if (m.material[k].len == s.len && !memcmp(buf + m.material[k].off, buf + s.off, s.len))
                    cur = k;
            if (cur < 0 && m.nmaterials < FSP_OBJ_MAX_MATERIALS) {
                cur = m.nmaterials;
                m.material[cur] = s;
            }
            if (cur < 0 || cur == m.nmaterials)
                m.nmaterials++;
        }
    }
    for (k = 0; k < m.nmaterials && k < FSP_OBJ_MAX_MATERIALS; k++)
        if (m.most < 0 || m.faces[k] > m.faces[m.most])
            m.most = k;
    *out = m;
    return FSP_OK;
}

/* 1 when w (n bytes) is a whole number as strtod reads it. */
static int is_number(const char *w, size_t n)
{
    char tmp[64], *e;
    if (n == 0 || n >= sizeof tmp)
        return 0;
    memcpy(tmp, w, n);
    tmp[n] = '\0';
    (void)strtod(tmp, &e);
    return *e == '\0';
}

/* Skips the options of a map statement (-o u [v [w]], -s, -t, -mm base gain, -bm, ...)
 * and leaves the file name in s; FSP_E_SYNTAX for an option without its values, an unknown
 * option or no name. */
static fsp_result map_name(fspi_text *t, const char *buf, fsp_text_span *s, const char *field,
                           fsp_diag *diag)
{
    static const char *const one[] = { "-blendu", "-blendv", "-boost", "-cc", "-clamp",
                                       "-texres", "-bm", "-imfchan", "-type" };
    for (;;) {
        const char *save = t->lp, *w;
        size_t n, k;
        int args = -1, upto = 0;
        if (!fspi_text_word(t, &w, &n))
            break;
        if (n < 2 || w[0] != '-' || is_number(w, n)) {
            t->lp = save;
            break;
        }
        for (k = 0; k < sizeof one / sizeof one[0]; k++)
            if (word_is(w, n, one[k]))
                args = 1;
        if (word_is(w, n, "-mm"))
            args = 2;
        if (word_is(w, n, "-o") || word_is(w, n, "-s") || word_is(w, n, "-t")) {
            args = 1;
            upto = 3;
        }
        if (args < 0) {
            t->lp = w;
            return fspi_text_fail(t, diag, FSP_E_SYNTAX, field, "unknown option '%.*s'",
                                  (int)(n < 40 ? n : 40), w);
        }
        for (k = 0; k < (size_t)(upto ? upto : args); k++) {
            const char *v, *before = t->lp;
            size_t vn;
            int numeric = upto || word_is(w, n, "-mm") || word_is(w, n, "-boost") ||
                          word_is(w, n, "-texres") || word_is(w, n, "-bm");
            if (!fspi_text_word(t, &v, &vn) || (numeric && !is_number(v, vn))) {
                if (k >= (size_t)args) { /* -o, -s, -t: the second and third are optional */
                    t->lp = before;
                    break;
                }
                return fspi_text_fail(t, diag, FSP_E_SYNTAX, field, "option '%.*s' needs %s",
                                      (int)n, w, numeric ? "a number" : "a value");
            }
        }
    }
    if (!rest_name(t, buf, s))
        return fspi_text_fail(t, diag, FSP_E_SYNTAX, field, "expected an image file name");
    return FSP_OK;
}

fsp_result fsp_mtl_find_texture(fsp_mtl_texture *out, const char *buf, size_t len,
                                const char *name, size_t name_len, fsp_diag *diag)
{
    /* Statements of the MTL format and its common extensions (PBR, Blender, 3ds Max). */
    static const char *const known[] = {
        "Ka", "Kd", "Ks", "Ke", "Kt", "Tf", "Ns", "Ni", "Nr", "d", "Tr", "illum", "sharpness",
        "Pr", "Pm", "Ps", "Pc", "Pcr", "aniso", "anisor", "map_Ka", "map_Ks", "map_Ke",
        "map_Ns", "map_d", "map_Tr", "map_bump", "map_Bump", "bump", "disp", "decal", "refl",
        "norm", "map_Pr", "map_Pm", "map_Ps", "map_refl", "map_Disp", "map_Norm"
    };
    fsp_mtl_texture m;
    fspi_text t;
    fsp_result r;
    int in = 0;
    assert(out && (buf || !len));
    memset(&m, 0, sizeof m);
    fspi_text_init(&t, buf, len);
    while (fspi_text_next_line(&t)) {
        const char *w;
        size_t n, k;
        fsp_text_span s;
        int is_known = 0;
        fspi_text_word(&t, &w, &n);
        if (word_is(w, n, "newmtl")) {
            if (!rest_name(&t, buf, &s))
                return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "newmtl", "expected a material name");
            if (name) /* the first of that name */
                in = !m.material_line && s.len == name_len && !memcmp(buf + s.off, name, name_len);
            else      /* each in turn until one has an image */
                in = !m.map.len;
            if (in)
                m.material_line = s.line;
            continue;
        }
        if (word_is(w, n, "map_Kd")) {
            if ((r = map_name(&t, buf, &s, "map_Kd", diag)) != FSP_OK)
                return r;
            if (in && !m.map.len)
                m.map = s;
            continue;
        }
        for (k = 0; k < sizeof known / sizeof known[0]; k++)
            is_known |= word_is(w, n, known[k]);
        if (!is_known) {
            if (!m.unknown)
                m.unknown_line = t.line;
            m.unknown++;
        }
        t.lp = t.lend;
    }
    /* NULL asks for the first material with an image: one without is not it. */
    if (!name && !m.map.len)
        m.material_line = 0;
    *out = m;
    return FSP_OK;
}

/* ---- VTK legacy ASCII ---- */

/* Moves to the next word, across lines; 0 at the end of the input. */
static int vtk_more(fspi_text *t)
{
    while (fspi_text_line_done(t))
        if (!fspi_text_next_line(t))
            return 0;
    return 1;
}

static fsp_result vtk_real(fspi_text *t, fsp_real *v, const char *field, fsp_diag *diag)
{
    if (!vtk_more(t))
        return fspi_diag_fail(diag, FSP_E_TRUNCATED, t->line, field, "input ends early");
    return fspi_text_real(t, v, field, diag);
}

static fsp_result vtk_int(fspi_text *t, long hi, int *v, const char *field, fsp_diag *diag)
{
    if (!vtk_more(t))
        return fspi_diag_fail(diag, FSP_E_TRUNCATED, t->line, field, "input ends early");
    return fspi_text_int(t, 0, hi, v, field, diag);
}

static fsp_result vtk_word(fspi_text *t, const char **w, size_t *n, const char *field, fsp_diag *diag)
{
    if (!vtk_more(t))
        return fspi_diag_fail(diag, FSP_E_TRUNCATED, t->line, field, "input ends early");
    fspi_text_word(t, w, n);
    return FSP_OK;
}

static int vtk_numeric_type(const char *w, size_t n)
{
    static const char *const types[] = { "bit", "unsigned_char", "char", "unsigned_short", "short",
                                         "unsigned_int", "int", "unsigned_long", "long", "float",
                                         "double", "vtktypeint64", "vtktypeuint64" };
    size_t i;
    for (i = 0; i < sizeof types / sizeof types[0]; i++)
        if (word_is(w, n, types[i]))
            return 1;
    return 0;
}

/* Reads `count` numbers; keeps the first `keep` of every `stride` into out[i][..] when out. */
static fsp_result vtk_values(fspi_text *t, long count, int stride, int keep, fsp_real *out,
                             int out_stride, const char *field, fsp_diag *diag)
{
    long i;
    fsp_result r;
    for (i = 0; i < count * stride; i++) {
        fsp_real v;
        if ((r = vtk_real(t, &v, field, diag)) != FSP_OK)
            return r;
        if (out && (int)(i % stride) < keep)
            out[(i / stride) * out_stride + i % stride] = v;
    }
    return FSP_OK;
}

static fsp_result vtk_pass(reader *rd, const char *buf, size_t len, fsp_diag *diag)
{
    static const char magic[] = "# vtk DataFile Version ";
    fspi_text t;
    fsp_result r;
    const char *w, *p = buf, *end = buf + len, *nl;
    size_t n;
    int npoints = -1, ncells = 0, attr_n = 0, in_points = 0, in_data = 0, k;

    /* Line 1 (the magic, which begins with '#') and line 2 (a free title) are read raw. */
    if (len == 0)
        return fspi_diag_fail(diag, FSP_E_TRUNCATED, 1, "magic", "empty input");
    if (len < sizeof magic - 1 || memcmp(buf, magic, sizeof magic - 1) != 0)
        return fspi_diag_fail(diag, FSP_E_MAGIC, 1, "magic", "expected '# vtk DataFile Version'");
    nl = memchr(p, '\n', len);
    {
        const char *v = buf + sizeof magic - 1;
        if (!nl || !(v < nl && v[0] >= '1' && v[0] <= '5' && v + 1 < nl && v[1] == '.'))
            return fspi_diag_fail(diag, nl ? FSP_E_VERSION : FSP_E_TRUNCATED, 1, "version",
                                 "expected a version 1.0 to 5.x");
    }
    p = nl + 1;
    nl = memchr(p, '\n', (size_t)(end - p));
    if (!nl)
        return fspi_diag_fail(diag, FSP_E_TRUNCATED, 2, "title", "input ends in the title line");
    p = nl + 1;
    fspi_text_init(&t, p, (size_t)(end - p));
    t.line = 2;
    if ((r = vtk_word(&t, &w, &n, "format", diag)) != FSP_OK)
        return r;
    if (word_is(w, n, "BINARY"))
        return fspi_text_fail(&t, diag, FSP_E_UNSUPPORTED, "format", "BINARY VTK files are not supported");
    if (!word_is(w, n, "ASCII"))
        return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "format", "expected ASCII, got '%s'", t.word);
    if ((r = vtk_word(&t, &w, &n, "DATASET", diag)) != FSP_OK)
        return r;
    if (!word_is(w, n, "DATASET"))
        return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "DATASET", "expected DATASET, got '%s'", t.word);
    if ((r = vtk_word(&t, &w, &n, "DATASET", diag)) != FSP_OK)
        return r;
    if (!word_is(w, n, "POLYDATA"))
        return fspi_text_fail(&t, diag, FSP_E_UNSUPPORTED, "DATASET",
                             "only POLYDATA is supported, got '%s'", t.word);

    while (vtk_more(&t)) {
        fspi_text_word(&t, &w, &n);
        if (word_is(w, n, "POINTS")) {
            if (npoints >= 0)
                return fspi_text_fail(&t, diag, FSP_E_DUPLICATE, "POINTS", "POINTS given twice");
            if ((r = vtk_int(&t, FSP_MESH_MAX_VERTICES, &npoints, "POINTS", diag)) != FSP_OK)
                return r == FSP_E_RANGE ? FSP_E_TOO_LARGE : r;
            if ((r = vtk_word(&t, &w, &n, "POINTS", diag)) != FSP_OK)
                return r;
            if (!vtk_numeric_type(w, n))
                return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "POINTS", "unknown type '%s'", t.word);
            for (k = 0; k < npoints; k++) {
                fsp_real q[3];
                int c;
                for (c = 0; c < 3; c++)
                    if ((r = vtk_real(&t, &q[c], "POINTS", diag)) != FSP_OK)
                        return r;
                if ((r = add_vertex(rd, &t, q, diag)) != FSP_OK)
                    return r;
            }
        } else if (word_is(w, n, "POLYGONS") || word_is(w, n, "VERTICES") || word_is(w, n, "LINES")) {
            int polys = word_is(w, n, "POLYGONS"), cells, size, used = 0;
            char kw[16];
            memcpy(kw, w, n);
            kw[n] = '\0';
            if ((r = vtk_int(&t, FSP_MESH_MAX_TRIANGLES, &cells, kw, diag)) != FSP_OK ||
                (r = vtk_int(&t, 0x7fffffffL, &size, kw, diag)) != FSP_OK)
                return r == FSP_E_RANGE ? FSP_E_TOO_LARGE : r;
            for (k = 0; k < cells; k++) {
                int cnt, j, idx[3] = { 0, 0, 0 };
                if ((r = vtk_int(&t, 1 << 20, &cnt, kw, diag)) != FSP_OK)
                    return r;
                used += cnt + 1;
                if (used > size)
                    return fspi_text_fail(&t, diag, FSP_E_SYNTAX, kw,
                                         "cells use more than the %d values given", size);
                if (polys && cnt < 3)
                    return fspi_text_fail(&t, diag, FSP_E_SYNTAX, kw, "a polygon needs 3 points, got %d", cnt);
                for (j = 0; j < cnt; j++) {
                    int v;
                    if ((r = vtk_int(&t, 0x7fffffffL, &v, kw, diag)) != FSP_OK)
                        return r;
                    if (v >= rd->nv)
                        return fspi_text_fail(&t, diag, FSP_E_RANGE, kw,
                                             "point index %d is outside 0..%d", v, rd->nv - 1);
                    if (!polys)
                        continue;
                    if (j == 0)
                        idx[0] = v;
                    else if (j >= 2 &&
                             (r = add_triangle(rd, &t, (uint32_t)idx[0], (uint32_t)idx[1], (uint32_t)v, diag)) != FSP_OK)
                        return r;
                    if ((r = add_corner(rd, &t, t.line, v, diag)) != FSP_OK)
                        return r;
                    idx[1] = v;
                }
                if (polys)
                    end_face(rd);
            }
            if (used != size)
                return fspi_text_fail(&t, diag, FSP_E_SYNTAX, kw,
                                     "cells use %d values, the header says %d", used, size);
            ncells += cells;
        } else if (word_is(w, n, "TRIANGLE_STRIPS") || word_is(w, n, "FIELD") || word_is(w, n, "METADATA")) {
            return fspi_text_fail(&t, diag, FSP_E_UNSUPPORTED, "section", "'%s' is not supported", t.word);
        } else if (word_is(w, n, "POINT_DATA") || word_is(w, n, "CELL_DATA")) {
            in_points = word_is(w, n, "POINT_DATA");
            in_data = 1;
            if ((r = vtk_int(&t, 0x7fffffffL, &attr_n, in_points ? "POINT_DATA" : "CELL_DATA", diag)) != FSP_OK)
                return r;
            if (attr_n != (in_points ? rd->nv : ncells))
                return fspi_text_fail(&t, diag, FSP_E_RANGE, in_points ? "POINT_DATA" : "CELL_DATA",
                                     "%d values for %d %s", attr_n, in_points ? rd->nv : ncells,
                                     in_points ? "points" : "cells");
        } else if (word_is(w, n, "SCALARS") || word_is(w, n, "COLOR_SCALARS") ||
                   word_is(w, n, "TEXTURE_COORDINATES") || word_is(w, n, "NORMALS") ||
                   word_is(w, n, "VECTORS")) {
            int scal = word_is(w, n, "SCALARS"), color = word_is(w, n, "COLOR_SCALARS");
            int tc = word_is(w, n, "TEXTURE_COORDINATES"), comps = 3;
            fsp_real *out = NULL;
            int out_stride = 0, keep = 0;
            char kw[24];
            memcpy(kw, w, n);
            kw[n] = '\0';
            if (!in_data)
                return fspi_text_fail(&t, diag, FSP_E_SYNTAX, kw, "%s outside POINT_DATA or CELL_DATA", kw);
            if ((r = vtk_word(&t, &w, &n, kw, diag)) != FSP_OK) /* the attribute's name */
                return r;
            if (color || tc) {
                if ((r = vtk_int(&t, 4, &comps, kw, diag)) != FSP_OK)
                    return r;
            }
            if (!color) {
                if ((r = vtk_word(&t, &w, &n, kw, diag)) != FSP_OK)
                    return r;
                if (!vtk_numeric_type(w, n))
                    return fspi_text_fail(&t, diag, FSP_E_SYNTAX, kw, "unknown type '%s'", t.word);
            }
            if (scal) {
                fspi_text save = t;
                comps = 1;
                if (vtk_more(&t) && !fspi_text_accept(&t, "LOOKUP_TABLE")) {
                    if ((r = vtk_int(&t, 4, &comps, kw, diag)) != FSP_OK)
                        return r;
                    save = t;
                } else {
                    t = save;
                }
                if (!vtk_more(&t) || !fspi_text_accept(&t, "LOOKUP_TABLE"))
                    return fspi_text_fail(&t, diag, FSP_E_SYNTAX, kw, "expected LOOKUP_TABLE");
                if ((r = vtk_word(&t, &w, &n, kw, diag)) != FSP_OK)
                    return r;
            }
            if (comps < 1)
                return fspi_text_fail(&t, diag, FSP_E_RANGE, kw, "%d components", comps);
            if (in_points && tc && comps >= 2) {
                rd->has_tc = 1;
                if (rd->store && rd->m->texcoords) {
                    out = &rd->m->texcoords[0][0];
                    out_stride = 2;
                    keep = 2;
                }
            }
            if (in_points && color && comps >= 3)
                rd->has_col = 1;
            if (color) {
                /* Colours are range-checked in both passes, so both agree. */
                int keep_colors = in_points && comps >= 3 && rd->store && rd->m->colors;
                for (k = 0; k < attr_n; k++) {
                    int c;
                    for (c = 0; c < comps; c++) {
                        fsp_real v;
                        if ((r = vtk_real(&t, &v, kw, diag)) != FSP_OK)
                            return r;
                        if (v < 0 || v > 1)
                            return fspi_text_fail(&t, diag, FSP_E_RANGE, kw, "colour %g is outside 0..1", v);
                        if (keep_colors && c < 3)
                            rd->m->colors[k][c] = (float)v;
                    }
                }
            } else if ((r = vtk_values(&t, attr_n, comps, keep, out, out_stride, kw, diag)) != FSP_OK) {
                return r;
            }
        } else {
            t.lp = w;
            return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "section", "unknown section '%s'", t.word);
        }
    }
    if (npoints < 0)
        return fspi_diag_fail(diag, FSP_E_MISSING, t.line, "POINTS", "the file has no POINTS");
    if (rd->nt == 0)
        return fspi_diag_fail(diag, FSP_E_MISSING, t.line, "POLYGONS", "the file has no polygons");
    return FSP_OK;
}

fsp_result fsp_mesh_read_vtk(fsp_mesh *mesh, const char *buf, size_t len, fsp_diag *diag)
{
    return read_two_pass(mesh, buf, len, diag, vtk_pass);
}

/* ---- PLY ---- */

typedef enum ply_type {
    PLY_NONE, PLY_I8, PLY_U8, PLY_I16, PLY_U16, PLY_I32, PLY_U32, PLY_F32, PLY_F64
} ply_type;

typedef enum ply_role {
    ROLE_SKIP, ROLE_X, ROLE_Y, ROLE_Z, ROLE_R, ROLE_G, ROLE_B, ROLE_S, ROLE_T, ROLE_FACE
} ply_role;

#define PLY_MAX_ELEMENTS 16
#define PLY_MAX_PROPS 32

typedef struct ply_prop {
    ply_type type, count_type; /* count_type != PLY_NONE: a list */
    ply_role role;
} ply_prop;

typedef struct ply_element {
    int kind; /* 0 other, 1 vertex, 2 face */
    long count;
    int nprops;
    ply_prop props[PLY_MAX_PROPS];
} ply_element;

typedef struct ply_header {
    int format; /* 0 ascii, 1 little endian, 2 big endian */
    int nelements;
    ply_element el[PLY_MAX_ELEMENTS];
    size_t data; /* offset of the first byte after end_header */
    int line;    /* the line of end_header */
} ply_header;

static ply_type ply_type_of(const char *w, size_t n)
{
    static const struct {
        const char *name;
        ply_type type;
    } names[] = { { "char", PLY_I8 },    { "int8", PLY_I8 },     { "uchar", PLY_U8 },
                  { "uint8", PLY_U8 },   { "short", PLY_I16 },   { "int16", PLY_I16 },
                  { "ushort", PLY_U16 }, { "uint16", PLY_U16 },  { "int", PLY_I32 },
                  { "int32", PLY_I32 },  { "uint", PLY_U32 },    { "uint32", PLY_U32 },
                  { "float", PLY_F32 },  { "float32", PLY_F32 }, { "double", PLY_F64 },
                  { "float64", PLY_F64 } };
    size_t i;
    for (i = 0; i < sizeof names / sizeof names[0]; i++)
        if (word_is(w, n, names[i].name))
            return names[i].type;
    return PLY_NONE;
}

static int ply_size(ply_type t)
{
    static const int sizes[] = { 0, 1, 1, 2, 2, 4, 4, 4, 8 };
    return sizes[t];
}

static ply_role ply_role_of(int kind, const char *w, size_t n)
{
    if (kind == 1) {
        if (word_is(w, n, "x"))
            return ROLE_X;
        if (word_is(w, n, "y"))
            return ROLE_Y;
        if (word_is(w, n, "z"))
            return ROLE_Z;
        if (word_is(w, n, "red"))
            return ROLE_R;
        if (word_is(w, n, "green"))
            return ROLE_G;
        if (word_is(w, n, "blue"))
            return ROLE_B;
        if (word_is(w, n, "s") || word_is(w, n, "u") || word_is(w, n, "texture_u") ||
            word_is(w, n, "texture_s"))
            return ROLE_S;
        if (word_is(w, n, "t") || word_is(w, n, "v") || word_is(w, n, "texture_v") ||
            word_is(w, n, "texture_t"))
            return ROLE_T;
    } else if (kind == 2 && (word_is(w, n, "vertex_indices") || word_is(w, n, "vertex_index"))) {
        return ROLE_FACE;
    }
    return ROLE_SKIP;
}

static fsp_result ply_read_header(ply_header *h, const char *buf, size_t len, fsp_diag *diag)
{
    fspi_text t;
    fsp_result r;
    const char *w;
    size_t n;
    int have_format = 0;
    memset(h, 0, sizeof *h);
    fspi_text_init(&t, buf, len);
    if (!fspi_text_next_line(&t))
        return fspi_diag_fail(diag, FSP_E_TRUNCATED, 1, "magic", "empty input");
    if (t.line != 1 || !fspi_text_accept(&t, "ply") || !fspi_text_line_done(&t))
        return fspi_text_fail(&t, diag, FSP_E_MAGIC, "magic", "expected 'ply' on line 1");
    for (;;) {
        if (!fspi_text_next_line(&t))
            return fspi_diag_fail(diag, FSP_E_TRUNCATED, t.line, "end_header", "the header has no end_header");
        fspi_text_word(&t, &w, &n);
        if (word_is(w, n, "comment") || word_is(w, n, "obj_info"))
            continue;
        if (word_is(w, n, "format")) {
            if (have_format)
                return fspi_text_fail(&t, diag, FSP_E_DUPLICATE, "format", "format given twice");
            if (fspi_text_accept(&t, "ascii"))
                h->format = 0;
            else if (fspi_text_accept(&t, "binary_little_endian"))
                h->format = 1;
            else if (fspi_text_accept(&t, "binary_big_endian"))
                h->format = 2;
            else
                return fspi_text_fail(&t, diag, FSP_E_UNSUPPORTED, "format", "unknown PLY format");
            if (!fspi_text_accept(&t, "1.0") || !fspi_text_line_done(&t))
                return fspi_text_fail(&t, diag, FSP_E_VERSION, "format", "only PLY version 1.0 is supported");
            have_format = 1;
        } else if (word_is(w, n, "element")) {
            ply_element *e;
            int count;
            if (h->nelements >= PLY_MAX_ELEMENTS)
                return fspi_text_fail(&t, diag, FSP_E_TOO_LARGE, "element", "more than %d elements", PLY_MAX_ELEMENTS);
            e = &h->el[h->nelements];
            if (!fspi_text_word(&t, &w, &n))
                return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "element", "element needs a name and a count");
            e->kind = word_is(w, n, "vertex") ? 1 : word_is(w, n, "face") ? 2 : 0;
            if ((r = fspi_text_int(&t, 0, FSP_MESH_MAX_TRIANGLES, &count, "element", diag)) != FSP_OK)
                return r == FSP_E_RANGE ? FSP_E_TOO_LARGE : r;
            if ((r = fspi_text_line_end(&t, "element", diag)) != FSP_OK)
                return r;
            if (e->kind == 1 && count > FSP_MESH_MAX_VERTICES)
                return fspi_text_fail(&t, diag, FSP_E_TOO_LARGE, "element", "more than %d vertices", FSP_MESH_MAX_VERTICES);
            e->count = count;
            h->nelements++;
        } else if (word_is(w, n, "property")) {
            ply_element *e = h->nelements ? &h->el[h->nelements - 1] : NULL;
            ply_prop *p;
            if (!e)
                return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "property", "property before any element");
            if (e->nprops >= PLY_MAX_PROPS)
                return fspi_text_fail(&t, diag, FSP_E_TOO_LARGE, "property", "more than %d properties", PLY_MAX_PROPS);
            p = &e->props[e->nprops];
            p->count_type = PLY_NONE;
            if (!fspi_text_word(&t, &w, &n))
                return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "property", "property needs a type");
            if (word_is(w, n, "list")) {
                if (!fspi_text_word(&t, &w, &n) || (p->count_type = ply_type_of(w, n)) == PLY_NONE ||
                    p->count_type == PLY_F32 || p->count_type == PLY_F64)
                    return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "property", "bad list count type");
                if (!fspi_text_word(&t, &w, &n))
                    return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "property", "list needs an item type");
            }
            if ((p->type = ply_type_of(w, n)) == PLY_NONE)
                return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "property", "unknown type '%s'", t.word);
            if (!fspi_text_word(&t, &w, &n))
                return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "property", "property needs a name");
            p->role = ply_role_of(e->kind, w, n);
            if ((p->role == ROLE_FACE) != (p->count_type != PLY_NONE) && p->role != ROLE_SKIP)
                return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "property", "'%s' has the wrong shape", t.word);
            if ((r = fspi_text_line_end(&t, "property", diag)) != FSP_OK)
                return r;
            e->nprops++;
        } else if (word_is(w, n, "end_header")) {
            break;
        } else {
            t.lp = w;
            return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "header", "unknown header line '%s'", t.word);
        }
    }
    if (!have_format)
        return fspi_diag_fail(diag, FSP_E_MISSING, t.line, "format", "the header has no format line");
    h->data = (size_t)(t.p - buf);
    h->line = t.line;
    return FSP_OK;
}

/* A cursor over the data: text words for ascii, bytes for binary. */
typedef struct ply_cursor {
    const ply_header *h;
    fspi_text t;
    const unsigned char *p, *end;
    long item;          /* for messages: the element item being read */
    const char *elname; /* and its element: "vertex", "face" or "element" */
} ply_cursor;

/* The line a fault is on: the text's in ascii; binary data has none (0), its messages name
 * the element and item instead, and diag->index is the item. */
static int ply_line(const ply_cursor *c)
{
    return c->h->format == 0 ? c->t.line : 0;
}

/* A fault at the item being read: its line (ascii) and index. */
static fsp_result ply_fail_at(const ply_cursor *c, fsp_diag *diag, fsp_result r)
{
    return fspi_diag_index(diag, (int)c->item, r);
}

static fsp_result ply_value(ply_cursor *c, ply_type type, fsp_real *v, const char *field, fsp_diag *diag)
{
    unsigned char b[8];
    int k, n = ply_size(type);
    if (c->h->format == 0) {
        fsp_result r;
        if (!vtk_more(&c->t))
            return fspi_diag_fail(diag, FSP_E_TRUNCATED, c->t.line, field, "input ends early");
        r = fspi_text_real(&c->t, v, field, diag);
        if (r == FSP_OK && type != PLY_F32 && type != PLY_F64 && *v != floor(*v))
            return fspi_text_fail(&c->t, diag, FSP_E_SYNTAX, field, "an integer property holds %g",
                                  *v);
        return r;
    }
    if (c->end - c->p < n)
        return ply_fail_at(c, diag, fspi_diag_fail(diag, FSP_E_TRUNCATED, 0, c->elname,
                                                   "%s %ld: the binary data ends early in its %s",
                                                   c->elname, c->item, field));
    for (k = 0; k < n; k++)
        b[k] = c->h->format == 1 ? c->p[k] : c->p[n - 1 - k]; /* to little endian */
    c->p += n;
    switch (type) {
    case PLY_I8: *v = (fsp_real)(signed char)b[0]; break;
    case PLY_U8: *v = (fsp_real)b[0]; break;
    case PLY_I16: *v = (fsp_real)(int16_t)(uint16_t)(b[0] | b[1] << 8); break;
    case PLY_U16: *v = (fsp_real)(uint16_t)(b[0] | b[1] << 8); break;
    case PLY_I32:
    case PLY_U32:
    case PLY_F32: {
        uint32_t u = (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
        if (type == PLY_I32) {
            *v = (fsp_real)(int32_t)u;
        } else if (type == PLY_U32) {
            *v = (fsp_real)u;
        } else {
            float f;
            memcpy(&f, &u, 4);
            *v = f;
        }
        break;
    }
    default: {
        uint64_t u = 0;
        double d;
        for (k = 7; k >= 0; k--)
            u = u << 8 | b[k];
        memcpy(&d, &u, 8);
        *v = d;
        break;
    }
    }
    if (!isfinite(*v))
        return ply_fail_at(c, diag, fspi_diag_fail(diag, FSP_E_NOT_FINITE, 0, c->elname,
                                                   "%s %ld: a %s that is not finite", c->elname,
                                                   c->item, field));
    return FSP_OK;
}

static fsp_result ply_pass(reader *rd, const char *buf, size_t len, fsp_diag *diag)
{
    ply_header h;
    ply_cursor c;
    fsp_result r;
    int e, k;
    long i;
    if ((r = ply_read_header(&h, buf, len, diag)) != FSP_OK)
        return r;
    memset(&c, 0, sizeof c);
    c.h = &h;
    fspi_text_init(&c.t, buf + h.data, len - h.data);
    c.t.line = h.line;
    c.p = (const unsigned char *)buf + h.data;
    c.end = (const unsigned char *)buf + len;
    for (e = 0; e < h.nelements; e++) {
        const ply_element *el = &h.el[e];
        int has_xyz = 0, has_rgb = 0, has_st = 0;
        for (k = 0; k < el->nprops; k++) {
            if (el->props[k].role >= ROLE_X && el->props[k].role <= ROLE_Z)
                has_xyz |= 1 << (el->props[k].role - ROLE_X);
            has_rgb |= el->props[k].role >= ROLE_R && el->props[k].role <= ROLE_B;
            has_st |= el->props[k].role == ROLE_S || el->props[k].role == ROLE_T;
        }
        if (el->kind == 1 && has_xyz != 7)
            return fspi_diag_fail(diag, FSP_E_MISSING, h.line, "vertex", "the vertex element has no x y z");
        if (el->kind == 1) {
            rd->has_col = has_rgb;
            rd->has_tc = has_st;
        }
        for (i = 0; i < el->count; i++) {
            fsp_real xyz[3] = { 0, 0, 0 }, rgb[3] = { 0, 0, 0 }, st[2] = { 0, 0 };
            long first = -1, prev = -1;
            c.item = i;
            c.elname = el->kind == 1 ? "vertex" : el->kind == 2 ? "face" : "element";
            for (k = 0; k < el->nprops; k++) {
                const ply_prop *p = &el->props[k];
                fsp_real v;
                if (p->count_type != PLY_NONE) {
                    fsp_real cnt;
                    long j, m;
                    if ((r = ply_value(&c, p->count_type, &cnt, "list", diag)) != FSP_OK)
                        return r;
                    if (cnt < 0 || cnt > 1 << 20)
                        return ply_fail_at(&c, diag, fspi_diag_fail(diag, FSP_E_RANGE, ply_line(&c), c.elname,
                                                                    "%s %ld: a list of %g items", c.elname, i, cnt));
                    m = (long)cnt;
                    if (p->role == ROLE_FACE && m < 3)
                        return fspi_diag_index(diag, (int)i, fspi_diag_fail(diag, FSP_E_SYNTAX, ply_line(&c), "face",
                                                                          "face %ld has %ld corners", i, m));
                    for (j = 0; j < m; j++) {
                        if ((r = ply_value(&c, p->type, &v, "list", diag)) != FSP_OK)
                            return r;
                        if (p->role != ROLE_FACE)
                            continue;
                        if (v < 0 || v >= rd->nv || v != floor(v))
                            return fspi_diag_index(diag, (int)i,
                                                   fspi_diag_fail(diag, FSP_E_RANGE, ply_line(&c), "face",
                                                                  "face %ld: vertex index %g is outside 0..%d",
                                                                  i, v, rd->nv - 1));
                        if (j == 0)
                            first = (long)v;
                        else if (j >= 2 &&
                                 (r = add_triangle(rd, &c.t, (uint32_t)first, (uint32_t)prev, (uint32_t)v, diag)) != FSP_OK)
                            return r;
                        if ((r = add_corner(rd, &c.t, h.format == 0 ? c.t.line : 0, (long)v, diag)) != FSP_OK)
                            return r;
                        prev = (long)v;
                    }
                    if (p->role == ROLE_FACE)
                        end_face(rd);
                    continue;
                }
                if ((r = ply_value(&c, p->type, &v, "property", diag)) != FSP_OK)
                    return r;
                if (p->role >= ROLE_X && p->role <= ROLE_Z) {
                    xyz[p->role - ROLE_X] = v;
                } else if (p->role >= ROLE_R && p->role <= ROLE_B) {
                    fsp_real x = p->type == PLY_F32 || p->type == PLY_F64 ? v : v / 255.0;
                    if (x < 0 || x > 1)
                        return fspi_diag_index(diag, (int)i,
                                               fspi_diag_fail(diag, FSP_E_RANGE, ply_line(&c), "colour",
                                                              "vertex %ld: colour %g is outside its range",
                                                              i, v));
                    rgb[p->role - ROLE_R] = x;
                } else if (p->role == ROLE_S || p->role == ROLE_T) {
                    st[p->role == ROLE_T] = v;
                }
            }
            if (el->kind == 1) {
                if (rd->store && rd->nv < rd->m->max_vertices) {
                    if (rd->m->colors)
                        for (k = 0; k < 3; k++)
                            rd->m->colors[rd->nv][k] = (float)rgb[k];
                    if (rd->m->texcoords) {
                        rd->m->texcoords[rd->nv][0] = st[0];
                        rd->m->texcoords[rd->nv][1] = st[1];
                    }
                }
                if ((r = add_vertex(rd, &c.t, xyz, diag)) != FSP_OK)
                    return r;
            }
        }
    }
    if (h.format == 0 ? vtk_more(&c.t) : c.p != c.end)
        return h.format == 0
                   ? fspi_diag_fail(diag, FSP_E_SYNTAX, c.t.line, "data", "data after the last element")
                   : fspi_diag_fail(diag, FSP_E_SYNTAX, 0, "data", "%ld bytes after the last element",
                                    (long)(c.end - c.p));
    if (rd->nv == 0 || rd->nt == 0)
        return fspi_diag_fail(diag, FSP_E_MISSING, ply_line(&c), rd->nv ? "face" : "vertex",
                             "the file has no %s", rd->nv ? "face" : "vertex");
    return FSP_OK;
}

fsp_result fsp_mesh_read_ply(fsp_mesh *mesh, const char *buf, size_t len, fsp_diag *diag)
{
    return read_two_pass(mesh, buf, len, diag, ply_pass);
}
