/* src/mesh.c — mesh readers over caller buffers (see include/facespline/mesh.h). */
#include <assert.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "facespline/mesh.h"
#include "text_int.h"

typedef struct obj_out {
    fsp_real *v;
    int *fstart, *fv, *fline;
} obj_out;

static int word_is(const char *w, size_t n, const char *s)
{
    return strlen(s) == n && memcmp(w, s, n) == 0;
}

/* One face entry "i", "i/t", "i//n", "i/t/n": the vertex index, 0-based. */
static fsp_result face_index(fsp_text *t, const char *w, size_t n, int nv_so_far, int nv_total,
                             int *out, fsp_diag *diag)
{
    char tmp[24], *endp;
    size_t k = 0;
    long x;
    while (k < n && w[k] != '/')
        k++;
    if (k == 0 || k >= sizeof tmp)
        return fsp_text_fail(t, diag, k == 0 ? FSP_E_SYNTAX : FSP_E_RANGE, "f",
                             "f: '%s' is not a vertex index", t->word);
    memcpy(tmp, w, k);
    tmp[k] = '\0';
    errno = 0;
    x = strtol(tmp, &endp, 10);
    if (endp != tmp + k || tmp[0] == '+' || tmp[0] == ' ')
        return fsp_text_fail(t, diag, FSP_E_SYNTAX, "f", "f: '%s' is not a vertex index",
                             t->word);
    if (k < n) { /* the texture and normal parts: digits, '-' and '/' only */
        size_t i;
        for (i = k; i < n; i++)
            if (!(w[i] == '/' || w[i] == '-' || (w[i] >= '0' && w[i] <= '9')))
                return fsp_text_fail(t, diag, FSP_E_SYNTAX, "f",
                                     "f: '%s' is not a vertex index", t->word);
    }
    if (x < 0)
        x += (long)nv_so_far + 1;
    if (errno == ERANGE || x < 1 || x > nv_total)
        return fsp_text_fail(t, diag, FSP_E_RANGE, "f",
                             "f: '%s' names no vertex (the file has %d)", t->word, nv_total);
    *out = (int)(x - 1);
    return FSP_OK;
}

/* One pass over the file. Without `o` it counts (nv_total unknown: -1 allows any
 * positive index up to the final count, checked at the end); with `o` it stores. */
static fsp_result obj_pass(fsp_obj_counts *cnt, const obj_out *o, int nv_total, const char *buf,
                           size_t len, fsp_diag *diag, int *max_index, int *max_line)
{
    fsp_text t;
    fsp_result r;
    int nv = 0, nf = 0, ni = 0;
    *max_index = -1;
    *max_line = 0;
    fsp_text_init(&t, buf, len);
    while (fsp_text_next_line(&t)) {
        const char *w;
        size_t n;
        fsp_text_word(&t, &w, &n);
        if (word_is(w, n, "v")) {
            fsp_real x[3], extra;
            int i;
            if (nv >= FSP_OBJ_MAX_VERTICES)
                return fsp_text_fail(&t, diag, FSP_E_TOO_LARGE, "v",
                                     "v: more than %d vertices", FSP_OBJ_MAX_VERTICES);
            for (i = 0; i < 3; i++)
                if ((r = fsp_text_real(&t, &x[i], "v", diag)) != FSP_OK)
                    return r;
            for (i = 0; i < 3 && !fsp_text_line_done(&t); i++)
                if ((r = fsp_text_real(&t, &extra, "v", diag)) != FSP_OK)
                    return r;
            if (i == 2)
                return fsp_text_fail(&t, diag, FSP_E_SYNTAX, "v",
                                     "v: expected 3, 4 or 6 numbers, got 5");
            if ((r = fsp_text_line_end(&t, "v", diag)) != FSP_OK)
                return r;
            if (o)
                memcpy(o->v + 3 * nv, x, sizeof x);
            nv++;
        } else if (word_is(w, n, "f")) {
            int k = 0;
            if (nf >= FSP_OBJ_MAX_FACES)
                return fsp_text_fail(&t, diag, FSP_E_TOO_LARGE, "f", "f: more than %d faces",
                                     FSP_OBJ_MAX_FACES);
            if (o) {
                o->fstart[nf] = ni;
                if (o->fline)
                    o->fline[nf] = t.line;
            }
            while (fsp_text_word(&t, &w, &n)) {
                int idx = 0;
                if (ni >= FSP_OBJ_MAX_INDICES)
                    return fsp_text_fail(&t, diag, FSP_E_TOO_LARGE, "f",
                                         "f: more than %d face entries", FSP_OBJ_MAX_INDICES);
                r = face_index(&t, w, n, nv, nv_total < 0 ? FSP_OBJ_MAX_VERTICES : nv_total,
                               &idx, diag);
                if (r != FSP_OK)
                    return r;
                if (idx > *max_index) {
                    *max_index = idx;
                    *max_line = t.line;
                }
                if (o)
                    o->fv[ni] = idx;
                ni++;
                k++;
            }
            if (k < 3)
                return fsp_text_fail(&t, diag, FSP_E_RANGE, "f",
                                     "f: a face needs 3 vertices, this one has %d", k);
            nf++;
        } else if (word_is(w, n, "vt") || word_is(w, n, "vn") || word_is(w, n, "vp") ||
                   word_is(w, n, "o") || word_is(w, n, "g") || word_is(w, n, "s") ||
                   word_is(w, n, "usemtl") || word_is(w, n, "mtllib") || word_is(w, n, "l")) {
            continue;
        } else {
            t.lp = w;
            return fsp_text_fail(&t, diag, FSP_E_SYNTAX, "obj", "unknown keyword '%s'",
                                 t.word);
        }
    }
    if (o)
        o->fstart[nf] = ni;
    if (nv == 0 || nf == 0)
        return fsp_diag_fail(diag, FSP_E_MISSING, t.line, "obj", "the file has %s",
                             nv == 0 ? "no vertex (v line)" : "no face (f line)");
    cnt->vertices = nv;
    cnt->faces = nf;
    cnt->indices = ni;
    return FSP_OK;
}

static fsp_result obj_check(fsp_obj_counts *c, const char *buf, size_t len, fsp_diag *diag)
{
    int mi, ml;
    fsp_result r = obj_pass(c, NULL, -1, buf, len, diag, &mi, &ml);
    if (r != FSP_OK)
        return r;
    if (mi >= c->vertices)
        return fsp_diag_fail(diag, FSP_E_RANGE, ml, "f",
                             "f: vertex %d does not exist (the file has %d)", mi + 1,
                             c->vertices);
    return FSP_OK;
}

fsp_result fsp_obj_count(fsp_obj_counts *counts, const char *buf, size_t len, fsp_diag *diag)
{
    fsp_obj_counts c;
    fsp_result r;
    assert(counts && (buf || len == 0));
    r = obj_check(&c, buf ? buf : "", len, diag);
    if (r == FSP_OK)
        *counts = c;
    return r;
}

fsp_result fsp_obj_read(fsp_real *vertices, int *face_start, int *face_vertices,
                        int *face_line, fsp_obj_counts *got, const fsp_obj_counts *cap,
                        const char *buf, size_t len, fsp_diag *diag)
{
    fsp_obj_counts c, c2;
    obj_out o;
    int mi, ml;
    fsp_result r;
    assert(vertices && face_start && face_vertices && got && cap && (buf || len == 0));
    if (!buf)
        buf = "";
    r = obj_check(&c, buf, len, diag);
    if (r != FSP_OK)
        return r;
    if (c.vertices > cap->vertices || c.faces > cap->faces || c.indices > cap->indices)
        return fsp_diag_fail(diag, FSP_E_BUFFER, 0, "obj",
                             "the file needs %d vertices, %d faces, %d indices", c.vertices,
                             c.faces, c.indices);
    o.v = vertices;
    o.fstart = face_start;
    o.fv = face_vertices;
    o.fline = face_line;
    r = obj_pass(&c2, &o, c.vertices, buf, len, diag, &mi, &ml);
    assert(r == FSP_OK);
    *got = c2;
    return r;
}
