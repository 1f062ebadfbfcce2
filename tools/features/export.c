/* tools/features/export.c — OBJ, PLY and glTF 2.0 writers for a tessellated mask. */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "export.h"
#include "tool.h"

int tool_mesh_build(tool_mesh *m, const fsp_mask *mask, int nu, int nw)
{
    fsp_tess t;
    int nv, ni, tris;
    memset(m, 0, sizeof *m);
    if (nu == 0)
        nu = FSP_TESS_DEFAULT_NU;
    if (nw == 0)
        nw = FSP_TESS_DEFAULT_NW;
    if (nu < 2 || nu > FSP_TESS_MAX || nw < 2 || nw > FSP_TESS_MAX) {
        tool_error("resolution %d x %d is outside 2..%d", nu, nw, FSP_TESS_MAX);
        return -1;
    }
    nv = fsp_tess_vertex_count(nu, nw);
    ni = fsp_tess_index_count(nu, nw);
    m->positions = malloc(sizeof(float) * 3 * (size_t)nv);
    m->normals = malloc(sizeof(float) * 3 * (size_t)nv);
    m->texcoords = malloc(sizeof(float) * 2 * (size_t)nv);
    m->indices = malloc(sizeof(uint32_t) * (size_t)ni);
    if (!m->positions || !m->normals || !m->texcoords || !m->indices) {
        tool_error("out of memory");
        tool_mesh_free(m);
        return -1;
    }
    memset(&t, 0, sizeof t);
    t.nu = nu;
    t.nw = nw;
    t.skip_trimmed = 1;
    t.positions = m->positions;
    t.normals = m->normals;
    t.texcoords = m->texcoords;
    t.indices = m->indices;
    tris = fsp_mask_tessellate(mask, &t);
    if (tris < 0) {
        tool_error("tessellation failed");
        tool_mesh_free(m);
        return -1;
    }
    m->nu = nu;
    m->nw = nw;
    m->nverts = nv;
    m->ntris = tris;
    return 0;
}

void tool_mesh_free(tool_mesh *m)
{
    free(m->positions);
    free(m->normals);
    free(m->texcoords);
    free(m->indices);
    memset(m, 0, sizeof *m);
}

int tool_morphs_build(tool_morphs *t, const tool_mesh *m, const fsp_mask *neutral,
                      const fsp_au_table *table, const fsp_au_weights *weights, int arkit)
{
    static fsp_mask dmask;
    static fsp_real delta[FSP_MASK_ROWS][FSP_MASK_COLS][3];
    static fsp_mask posed;
    uint32_t *idx = malloc(sizeof(uint32_t) * (size_t)fsp_tess_index_count(m->nu, m->nw));
    float *scratch = malloc(sizeof(float) * 3 * (size_t)m->nverts);
    int a, r, c, i;
    memset(t, 0, sizeof *t);
    if (!idx || !scratch) {
        tool_error("out of memory");
        free(idx);
        free(scratch);
        return -1;
    }
    for (a = 0; a < table->nau; a++) {
        fsp_au_weights one;
        fsp_tess ts;
        const char *ark = arkit ? fsp_au_arkit_name(table->au[a].id) : NULL;
        fsp_result res;
        fsp_au_weights_clear(&one);
        one.w[a] = 1.0;
        res = fsp_facs_displacement(delta, neutral, table, &one);
        if (res != FSP_OK) {
            tool_error("the mask has no face frame: %s", fsp_result_string(res));
            goto fail;
        }
        fsp_mask_init(&dmask);
        for (r = 0; r < FSP_MASK_ROWS; r++)
            for (c = 0; c < FSP_MASK_COLS; c++)
                memcpy(dmask.cp[r][c], delta[r][c], sizeof delta[r][c]);
        t->deltas[a] = malloc(sizeof(float) * 3 * (size_t)m->nverts);
        t->ndeltas[a] = malloc(sizeof(float) * 3 * (size_t)m->nverts);
        t->n = a + 1;
        if (!t->deltas[a] || !t->ndeltas[a]) {
            tool_error("out of memory");
            goto fail;
        }
        /* positions: the displacement field itself, free of cancellation */
        memset(&ts, 0, sizeof ts);
        ts.nu = m->nu;
        ts.nw = m->nw;
        ts.positions = t->deltas[a];
        ts.indices = idx;
        fsp_mask_tessellate(&dmask, &ts);
        /* normals: those of the mask posed at intensity 1 minus the neutral ones */
        fsp_facs_pose(&posed, neutral, table, &one);
        ts.positions = scratch;
        ts.normals = t->ndeltas[a];
        fsp_mask_tessellate(&posed, &ts);
        for (i = 0; i < 3 * m->nverts; i++)
            t->ndeltas[a][i] -= m->normals[i];
        if (ark)
            snprintf(t->names[a], sizeof t->names[a], "%s", ark);
        else
            snprintf(t->names[a], sizeof t->names[a], "AU%s", table->au[a].id);
        t->weights[a] = weights ? (float)weights->w[a] : 0.0f;
    }
    free(idx);
    free(scratch);
    return 0;
fail:
    free(idx);
    free(scratch);
    tool_morphs_free(t);
    return -1;
}

void tool_morphs_free(tool_morphs *t)
{
    int a;
    for (a = 0; a < t->n; a++) {
        free(t->deltas[a]);
        free(t->ndeltas[a]);
        t->deltas[a] = t->ndeltas[a] = NULL;
    }
    t->n = 0;
}

/* ---- OBJ ---- */

int tool_write_obj(FILE *f, const tool_mesh *m, const char *mtllib)
{
    int i;
    fprintf(f, "# facerender export: tessellated facespline mask, %d vertices, %d triangles\n",
            m->nverts, m->ntris);
    if (mtllib && mtllib[0])
        fprintf(f, "mtllib %s\nusemtl face\n", mtllib);
    for (i = 0; i < m->nverts; i++)
        fprintf(f, "v %.9g %.9g %.9g\n", m->positions[3 * i], m->positions[3 * i + 1],
                m->positions[3 * i + 2]);
    /* OBJ puts the texture origin at the bottom left; the mask's t runs down the image. */
    for (i = 0; i < m->nverts; i++)
        fprintf(f, "vt %.9g %.9g\n", m->texcoords[2 * i], 1.0 - m->texcoords[2 * i + 1]);
    for (i = 0; i < m->nverts; i++)
        fprintf(f, "vn %.9g %.9g %.9g\n", m->normals[3 * i], m->normals[3 * i + 1],
                m->normals[3 * i + 2]);
    for (i = 0; i < m->ntris; i++) {
        unsigned a = m->indices[3 * i] + 1, b = m->indices[3 * i + 1] + 1,
                 c = m->indices[3 * i + 2] + 1;
        fprintf(f, "f %u/%u/%u %u/%u/%u %u/%u/%u\n", a, a, a, b, b, b, c, c, c);
    }
    return ferror(f) ? -1 : 0;
}

static int check_floats(const float *v, size_t n, int per, const char *what, const char *path)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (!isfinite(v[i])) {
            tool_error("%s: %s of vertex %zu: component %zu = %g is not finite (as a float); "
                       "nothing written", path, what, i / (size_t)per, i % (size_t)per,
                       (double)v[i]);
            return -1;
        }
    return 0;
}

int tool_mesh_check_finite(const tool_mesh *m, const tool_morphs *t, const char *path)
{
    size_t n = (size_t)m->nverts;
    int k;
    if (check_floats(m->positions, n * 3, 3, "position", path) ||
        check_floats(m->normals, n * 3, 3, "normal", path) ||
        check_floats(m->texcoords, n * 2, 2, "texture coordinate", path))
        return -1;
    for (k = 0; t && k < t->n; k++) {
        if (!isfinite(t->weights[k])) {
            tool_error("%s: morph target %s: weight %g is not finite; nothing written", path,
                       t->names[k], (double)t->weights[k]);
            return -1;
        }
        if (check_floats(t->deltas[k], n * 3, 3, t->names[k], path) ||
            check_floats(t->ndeltas[k], n * 3, 3, t->names[k], path))
            return -1;
    }
    return 0;
}

int tool_write_mtl(FILE *f, const char *texture)
{
    fprintf(f, "# facerender export\nnewmtl face\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nillum 1\n");
    if (texture && texture[0])
        fprintf(f, "map_Kd %s\n", texture);
    return ferror(f) ? -1 : 0;
}

/* ---- PLY (binary little endian) ---- */

static void put_u32(FILE *f, uint32_t v)
{
    unsigned char b[4];
    b[0] = (unsigned char)(v & 0xff);
    b[1] = (unsigned char)((v >> 8) & 0xff);
    b[2] = (unsigned char)((v >> 16) & 0xff);
    b[3] = (unsigned char)((v >> 24) & 0xff);
    fwrite(b, 1, 4, f);
}

static void put_f32(FILE *f, float x)
{
    uint32_t v;
    memcpy(&v, &x, 4);
    put_u32(f, v);
}

int tool_write_ply(FILE *f, const tool_mesh *m, const char *texture)
{
    int i;
    fprintf(f, "ply\nformat binary_little_endian 1.0\ncomment facerender export: tessellated facespline mask\n");
    if (texture && texture[0])
        fprintf(f, "comment TextureFile %s\n", texture);
    fprintf(f, "element vertex %d\n"
               "property float x\nproperty float y\nproperty float z\n"
               "property float nx\nproperty float ny\nproperty float nz\n"
               "property float s\nproperty float t\n"
               "element face %d\nproperty list uchar uint vertex_indices\nend_header\n",
            m->nverts, m->ntris);
    for (i = 0; i < m->nverts; i++) {
        put_f32(f, m->positions[3 * i]);
        put_f32(f, m->positions[3 * i + 1]);
        put_f32(f, m->positions[3 * i + 2]);
        put_f32(f, m->normals[3 * i]);
        put_f32(f, m->normals[3 * i + 1]);
        put_f32(f, m->normals[3 * i + 2]);
        put_f32(f, m->texcoords[2 * i]);
        put_f32(f, 1.0f - m->texcoords[2 * i + 1]);
    }
    for (i = 0; i < m->ntris; i++) {
        fputc(3, f);
        put_u32(f, m->indices[3 * i]);
        put_u32(f, m->indices[3 * i + 1]);
        put_u32(f, m->indices[3 * i + 2]);
    }
    return ferror(f) ? -1 : 0;
}

/* ---- glTF 2.0 ---- */

const char *tool_image_mime(const unsigned char *d, size_t n)
{
    if (n >= 8 && !memcmp(d, "\x89PNG\r\n\x1a\n", 8))
        return "image/png";
    if (n >= 3 && d[0] == 0xff && d[1] == 0xd8 && d[2] == 0xff)
        return "image/jpeg";
    return NULL;
}

/* The binary buffer: indices, positions, normals, texcoords, the targets, the image. */
typedef struct gl_layout {
    size_t off[4 + 2 * FSP_AU_MAX + 1], len[4 + 2 * FSP_AU_MAX + 1];
    int nviews;
    size_t total;
} gl_layout;

static size_t pad4(size_t n)
{
    return (n + 3) & ~(size_t)3;
}

static void put_le32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)(v & 0xff);
    p[1] = (unsigned char)((v >> 8) & 0xff);
    p[2] = (unsigned char)((v >> 16) & 0xff);
    p[3] = (unsigned char)((v >> 24) & 0xff);
}

static void put_floats(unsigned char *p, const float *v, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        uint32_t u;
        memcpy(&u, &v[i], 4);
        put_le32(p + 4 * i, u);
    }
}

static void minmax(const float *v, int n, int dim, float *lo, float *hi)
{
    int i, k;
    for (k = 0; k < dim; k++) {
        lo[k] = FLT_MAX;
        hi[k] = -FLT_MAX;
    }
    for (i = 0; i < n; i++)
        for (k = 0; k < dim; k++) {
            float x = v[dim * i + k];
            if (x < lo[k])
                lo[k] = x;
            if (x > hi[k])
                hi[k] = x;
        }
    if (n == 0)
        for (k = 0; k < dim; k++)
            lo[k] = hi[k] = 0;
}

/* A JSON string (names are ours, URIs percent-encoded by the caller). */
static void json_str(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            fprintf(f, "\\%c", c);
        else if (c < 0x20)
            fprintf(f, "\\u%04x", c);
        else
            fputc(c, f);
    }
    fputc('"', f);
}

/* A relative URI reference: RFC 3986 unreserved characters and '/' as they are, the rest
 * percent-encoded. */
static void json_uri(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
            c == '-' || c == '.' || c == '_' || c == '~' || c == '/')
            fputc(c, f);
        else
            fprintf(f, "%%%02X", c);
    }
    fputc('"', f);
}

static void base64(FILE *f, const unsigned char *d, size_t n)
{
    static const char tab[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    size_t i;
    for (i = 0; i + 2 < n; i += 3) {
        uint32_t v = (uint32_t)d[i] << 16 | (uint32_t)d[i + 1] << 8 | d[i + 2];
        fputc(tab[v >> 18], f);
        fputc(tab[(v >> 12) & 63], f);
        fputc(tab[(v >> 6) & 63], f);
        fputc(tab[v & 63], f);
    }
    if (n - i == 1) {
        uint32_t v = (uint32_t)d[i] << 16;
        fputc(tab[v >> 18], f);
        fputc(tab[(v >> 12) & 63], f);
        fputs("==", f);
    } else if (n - i == 2) {
        uint32_t v = (uint32_t)d[i] << 16 | (uint32_t)d[i + 1] << 8;
        fputc(tab[v >> 18], f);
        fputc(tab[(v >> 12) & 63], f);
        fputc(tab[(v >> 6) & 63], f);
        fputc('=', f);
    }
}

static void write_json(FILE *f, const tool_mesh *m, const tool_gltf_desc *d, const gl_layout *L,
                       int image_view)
{
    const tool_morphs *mo = d->morphs;
    int ntargets = mo ? mo->n : 0, i, acc;
    float lo[3], hi[3];
    int textured = (d->binary && image_view >= 0) || (!d->binary && d->texture_uri && d->texture_uri[0]);

    fprintf(f, "{\"asset\":{\"version\":\"2.0\",\"generator\":\"facerender %s\"},", FSP_VERSION_STRING);
    fprintf(f, "\"scene\":0,\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0,\"name\":\"face\"}],");
    /* the mesh */
    fprintf(f, "\"meshes\":[{\"name\":\"face\",\"primitives\":[{\"attributes\":"
               "{\"POSITION\":1,\"NORMAL\":2,\"TEXCOORD_0\":3},\"indices\":0,\"material\":0,\"mode\":4");
    if (ntargets) {
        fprintf(f, ",\"targets\":[");
        for (i = 0; i < ntargets; i++)
            fprintf(f, "%s{\"POSITION\":%d,\"NORMAL\":%d}", i ? "," : "", 4 + 2 * i, 5 + 2 * i);
        fprintf(f, "]");
    }
    fprintf(f, "}]");
    if (ntargets) {
        fprintf(f, ",\"weights\":[");
        for (i = 0; i < ntargets; i++)
            fprintf(f, "%s%.9g", i ? "," : "", mo->weights[i]);
        fprintf(f, "],\"extras\":{\"targetNames\":[");
        for (i = 0; i < ntargets; i++) {
            if (i)
                fputc(',', f);
            json_str(f, mo->names[i]);
        }
        fprintf(f, "]}");
    }
    fprintf(f, "}],");
    /* material, texture */
    fprintf(f, "\"materials\":[{\"name\":\"skin\",\"doubleSided\":true,\"pbrMetallicRoughness\":{");
    if (textured)
        fprintf(f, "\"baseColorTexture\":{\"index\":0},");
    fprintf(f, "\"metallicFactor\":0,\"roughnessFactor\":0.8}}],");
    if (textured) {
        fprintf(f, "\"samplers\":[{\"magFilter\":9729,\"minFilter\":9987,\"wrapS\":33071,\"wrapT\":33071}],"
                   "\"textures\":[{\"sampler\":0,\"source\":0}],\"images\":[{");
        if (d->binary)
            fprintf(f, "\"bufferView\":%d,\"mimeType\":\"%s\"", image_view, d->image_mime);
        else {
            fprintf(f, "\"uri\":");
            json_uri(f, d->texture_uri);
        }
        fprintf(f, "}],");
    }
    /* buffer views */
    fprintf(f, "\"bufferViews\":[");
    for (i = 0; i < L->nviews; i++) {
        fprintf(f, "%s{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu", i ? "," : "", L->off[i],
                L->len[i]);
        if (i == 0)
            fprintf(f, ",\"target\":34963");
        else if (i != image_view)
            fprintf(f, ",\"target\":34962");
        fprintf(f, "}");
    }
    fprintf(f, "],");
    /* accessors */
    fprintf(f, "\"accessors\":[{\"bufferView\":0,\"componentType\":5125,\"count\":%d,\"type\":\"SCALAR\"}",
            3 * m->ntris);
    minmax(m->positions, m->nverts, 3, lo, hi);
    fprintf(f, ",{\"bufferView\":1,\"componentType\":5126,\"count\":%d,\"type\":\"VEC3\","
               "\"min\":[%.9g,%.9g,%.9g],\"max\":[%.9g,%.9g,%.9g]}",
            m->nverts, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
    fprintf(f, ",{\"bufferView\":2,\"componentType\":5126,\"count\":%d,\"type\":\"VEC3\"}", m->nverts);
    fprintf(f, ",{\"bufferView\":3,\"componentType\":5126,\"count\":%d,\"type\":\"VEC2\"}", m->nverts);
    for (acc = 0; acc < ntargets; acc++) {
        minmax(mo->deltas[acc], m->nverts, 3, lo, hi);
        fprintf(f, ",{\"bufferView\":%d,\"componentType\":5126,\"count\":%d,\"type\":\"VEC3\","
                   "\"min\":[%.9g,%.9g,%.9g],\"max\":[%.9g,%.9g,%.9g],\"name\":",
                4 + 2 * acc, m->nverts, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
        json_str(f, mo->names[acc]);
        fprintf(f, "},{\"bufferView\":%d,\"componentType\":5126,\"count\":%d,\"type\":\"VEC3\"}",
                5 + 2 * acc, m->nverts);
    }
    fprintf(f, "],\"buffers\":[{\"byteLength\":%zu", L->total);
    if (!d->binary) {
        fprintf(f, ",\"uri\":\"data:application/octet-stream;base64,");
        /* the caller writes the base64 and the closing */
        return;
    }
    fprintf(f, "}]}");
}

int tool_write_gltf(FILE *f, const tool_mesh *m, const tool_gltf_desc *d)
{
    gl_layout L;
    unsigned char *bin;
    int ntargets = d->morphs ? d->morphs->n : 0, i, image_view = -1;
    size_t pos = 0;
    memset(&L, 0, sizeof L);
#define VIEW(bytes)                                                                            \
    do {                                                                                       \
        L.off[L.nviews] = pos;                                                                 \
        L.len[L.nviews] = (bytes);                                                             \
        pos = pad4(pos + (bytes));                                                             \
        L.nviews++;                                                                            \
    } while (0)
    VIEW(sizeof(uint32_t) * 3 * (size_t)m->ntris);
    VIEW(sizeof(float) * 3 * (size_t)m->nverts);
    VIEW(sizeof(float) * 3 * (size_t)m->nverts);
    VIEW(sizeof(float) * 2 * (size_t)m->nverts);
    for (i = 0; i < 2 * ntargets; i++)
        VIEW(sizeof(float) * 3 * (size_t)m->nverts);
    if (d->binary && d->image && d->image_len && d->image_mime) {
        image_view = L.nviews;
        VIEW(d->image_len);
    }
#undef VIEW
    L.total = pos;
    bin = calloc(1, pos ? pos : 1);
    if (!bin) {
        tool_error("out of memory");
        return -1;
    }
    for (i = 0; i < 3 * m->ntris; i++)
        put_le32(bin + L.off[0] + 4 * (size_t)i, m->indices[i]);
    put_floats(bin + L.off[1], m->positions, 3 * (size_t)m->nverts);
    put_floats(bin + L.off[2], m->normals, 3 * (size_t)m->nverts);
    put_floats(bin + L.off[3], m->texcoords, 2 * (size_t)m->nverts);
    for (i = 0; i < ntargets; i++) {
        put_floats(bin + L.off[4 + 2 * i], d->morphs->deltas[i], 3 * (size_t)m->nverts);
        put_floats(bin + L.off[5 + 2 * i], d->morphs->ndeltas[i], 3 * (size_t)m->nverts);
    }
    if (image_view >= 0)
        memcpy(bin + L.off[image_view], d->image, d->image_len);

    if (!d->binary) {
        write_json(f, m, d, &L, image_view);
        base64(f, bin, L.total);
        fprintf(f, "\"}]}\n");
    } else {
        /* GLB: header, JSON chunk padded with spaces, BIN chunk padded with zeros. */
        char *json = NULL;
        size_t jlen = 0, jpad;
        unsigned char h[12], ch[8];
        FILE *mf = open_memstream(&json, &jlen);
        if (!mf) {
            free(bin);
            tool_error("out of memory");
            return -1;
        }
        write_json(mf, m, d, &L, image_view);
        fclose(mf);
        jpad = pad4(jlen);
        memcpy(h, "glTF", 4);
        put_le32(h + 4, 2);
        put_le32(h + 8, (uint32_t)(12 + 8 + jpad + 8 + L.total));
        fwrite(h, 1, 12, f);
        put_le32(ch, (uint32_t)jpad);
        memcpy(ch + 4, "JSON", 4);
        fwrite(ch, 1, 8, f);
        fwrite(json, 1, jlen, f);
        for (; jlen < jpad; jlen++)
            fputc(' ', f);
        put_le32(ch, (uint32_t)L.total);
        memcpy(ch + 4, "BIN\0", 4);
        fwrite(ch, 1, 8, f);
        fwrite(bin, 1, L.total, f);
        free(json);
    }
    free(bin);
    return ferror(f) ? -1 : 0;
}
