/* src/facs.c — AU tables (facespline-au 1), expressions, blending, posing. */
#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "facespline/facs.h"
#include "text_int.h"

int fsp_au_id_side(const char *id, size_t len)
{
    size_t i, ndig;
    int number = 0;
    if (len == 0 || id[0] < '1' || id[0] > '9')
        return 0;
    for (i = 0; i < len && id[i] >= '0' && id[i] <= '9'; i++)
        number = number * 10 + (id[i] - '0');
    ndig = i;
    if (ndig > 2 || number < 1 || number > FSP_AU_NUMBER_MAX)
        return 0;
    if (i == len)
        return 'B';
    if (i + 1 == len && (id[i] == 'L' || id[i] == 'R'))
        return id[i];
    return 0;
}

static int name_eq(const char *a, const char *w, size_t n)
{
    return strlen(a) == n && memcmp(a, w, n) == 0;
}


/* The identifiers of the halves of a bilateral id ("12" -> "12L", "12R"). */
static void halves(const char *w, size_t len, char l[FSP_AU_ID_MAX], char r[FSP_AU_ID_MAX])
{
    memcpy(l, w, len);
    memcpy(r, w, len);
    l[len] = 'L';
    r[len] = 'R';
    l[len + 1] = r[len + 1] = '\0';
}

/* ---- reader ----
 * Two passes over the input: the first only checks it (keeping the few names it needs in
 * `st`), the second, run only when the first succeeded, fills the table. So a failed read
 * never touches the caller's table and the reader needs no large scratch. */

typedef struct au_state {
    int nau, nexpr;
    char ids[FSP_AU_MAX][FSP_AU_ID_MAX];
    char exprs[FSP_EXPR_MAX][FSP_NAME_MAX];
    int mode;                     /* 0 nothing open, 1 an AU, 2 an expression */
    int ncp, nuse;
    unsigned char seen[FSP_MASK_ROWS][FSP_MASK_COLS];
    char side;                    /* of the current AU: 'B', 'L', 'R' */
    char uses[FSP_EXPR_USE_MAX][FSP_AU_ID_MAX];
} au_state;

static int find_id(const au_state *st, const char *w, size_t len)
{
    int i;
    for (i = 0; i < st->nau; i++)
        if (name_eq(st->ids[i], w, len))
            return i;
    return -1;
}

/* Where the next word of the line starts (past blanks), so that a message about it gives
 * the word's own column. */
static const char *next_word(const fspi_text *t)
{
    const char *p = t->lp;
    while (p < t->lend && (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\f' || *p == '\v'))
        p++;
    return p;
}

static fsp_result read_id(fspi_text *t, char out[FSP_AU_ID_MAX], int *side, const char *field,
                          fsp_diag *diag)
{
    const char *w;
    size_t n;
    const char *at = next_word(t);
    if (!fspi_text_word(t, &w, &n))
        return fspi_text_fail(t, diag, FSP_E_SYNTAX, field, "expected an AU identifier, line ends");
    *side = n < FSP_AU_ID_MAX ? fsp_au_id_side(w, n) : 0;
    if (!*side) {
        t->lp = at;
        return fspi_text_fail(t, diag, FSP_E_SYNTAX, field,
                             "'%s' is not an AU identifier (1..%d, optionally L or R)",
                             t->word, FSP_AU_NUMBER_MAX);
    }
    memcpy(out, w, n);
    out[n] = '\0';
    return FSP_OK;
}

static fsp_result parse_au(fspi_text *t, au_state *st, fsp_au_table *out, fsp_diag *diag)
{
    char id[FSP_AU_ID_MAX], name[FSP_NAME_MAX], l[FSP_AU_ID_MAX], r[FSP_AU_ID_MAX];
    int side;
    size_t n;
    fsp_result res = read_id(t, id, &side, "au", diag);
    if (res != FSP_OK)
        return res;
    n = strlen(id);
    if (find_id(st, id, n) >= 0)
        return fspi_text_fail(t, diag, FSP_E_DUPLICATE, "au", "AU %s is defined twice", id);
    if (side == 'B') {
        halves(id, n, l, r);
        if (find_id(st, l, n + 1) >= 0 || find_id(st, r, n + 1) >= 0)
            return fspi_text_fail(t, diag, FSP_E_DUPLICATE, "au",
                                 "AU %s is already defined by its halves %s and %s", id, l, r);
    } else if (find_id(st, id, n - 1) >= 0) {
        return fspi_text_fail(t, diag, FSP_E_DUPLICATE, "au",
                             "AU %.*s is already defined as bilateral", (int)(n - 1), id);
    }
    if ((res = fspi_text_name(t, name, sizeof name, "au name", diag)) != FSP_OK)
        return res;
    if ((res = fspi_text_line_end(t, "au", diag)) != FSP_OK)
        return res;
    if (st->nau >= FSP_AU_MAX)
        return fspi_text_fail(t, diag, FSP_E_TOO_LARGE, "au", "more than %d action units",
                             FSP_AU_MAX);
    memcpy(st->ids[st->nau], id, sizeof id);
    if (out) {
        fsp_au *a = &out->au[st->nau];
        memset(a, 0, sizeof *a);
        memcpy(a->id, id, sizeof id);
        memcpy(a->name, name, sizeof name);
    }
    st->nau++;
    st->mode = 1;
    st->ncp = 0;
    st->side = (char)side;
    memset(st->seen, 0, sizeof st->seen);
    return FSP_OK;
}

static fsp_result parse_cp(fspi_text *t, au_state *st, fsp_au_table *out, fsp_diag *diag)
{
    int row, col, k;
    fsp_real d[3];
    fsp_result res;
    const char *at;
    static const char *const axes[3] = { "cp dx", "cp dy", "cp dz" };
    if (st->mode != 1)
        return fspi_text_fail(t, diag, FSP_E_SYNTAX, "cp", "outside an action unit");
    if ((res = fspi_text_int(t, 0, FSP_MASK_ROWS - 1, &row, "cp row", diag)) != FSP_OK)
        return res;
    at = next_word(t);
    if ((res = fspi_text_int(t, 0, FSP_MASK_COLS - 1, &col, "cp col", diag)) != FSP_OK)
        return res;
    if ((st->side == 'L' && col < FSP_MASK_COLS / 2) ||
        (st->side == 'R' && col >= FSP_MASK_COLS / 2)) {
        t->lp = at;
        return fspi_text_fail(t, diag, FSP_E_RANGE, "cp col",
                             "column %d is not on the %s side of a unilateral AU", col,
                             st->side == 'L' ? "left (8..15)" : "right (0..7)");
    }
    for (k = 0; k < 3; k++) {
        at = next_word(t);
        if ((res = fspi_text_real(t, &d[k], axes[k], diag)) != FSP_OK)
            return res;
        if (fabs(d[k]) > FSP_AU_MAX_DISPLACEMENT) {
            t->lp = at;
            return fspi_text_fail(t, diag, FSP_E_RANGE, axes[k],
                                 "%g is more than %d face-frame units (eye distances)",
                                 d[k], FSP_AU_MAX_DISPLACEMENT);
        }
    }
    if ((res = fspi_text_line_end(t, "cp", diag)) != FSP_OK)
        return res;
    if (st->seen[row][col])
        return fspi_diag_index(diag, row * FSP_MASK_COLS + col,
                               fspi_text_fail(t, diag, FSP_E_DUPLICATE, "cp",
                                              "control point (%d, %d) is given twice in AU %s",
                                              row, col, st->ids[st->nau - 1]));
    if (st->ncp >= FSP_AU_CP_MAX)
        return fspi_text_fail(t, diag, FSP_E_TOO_LARGE, "cp",
                             "more than %d control points in one AU", FSP_AU_CP_MAX);
    st->seen[row][col] = 1;
    if (out) {
        fsp_au_cp *p = &out->au[st->nau - 1].cp[st->ncp];
        p->row = row;
        p->col = col;
        memcpy(p->d, d, sizeof d);
        out->au[st->nau - 1].ncp = st->ncp + 1;
    }
    st->ncp++;
    return FSP_OK;
}

static fsp_result parse_expr(fspi_text *t, au_state *st, fsp_au_table *out, fsp_diag *diag)
{
    char name[FSP_NAME_MAX];
    int i;
    fsp_result res = fspi_text_name(t, name, sizeof name, "expr", diag);
    if (res != FSP_OK)
        return res;
    if ((res = fspi_text_line_end(t, "expr", diag)) != FSP_OK)
        return res;
    for (i = 0; i < st->nexpr; i++)
        if (!strcmp(st->exprs[i], name))
            return fspi_text_fail(t, diag, FSP_E_DUPLICATE, "expr",
                                 "expression '%s' is defined twice", name);
    if (st->nexpr >= FSP_EXPR_MAX)
        return fspi_text_fail(t, diag, FSP_E_TOO_LARGE, "expr", "more than %d expressions",
                             FSP_EXPR_MAX);
    memcpy(st->exprs[st->nexpr], name, sizeof name);
    if (out) {
        fsp_expr *e = &out->expr[st->nexpr];
        memset(e, 0, sizeof *e);
        memcpy(e->name, name, sizeof name);
    }
    st->nexpr++;
    st->mode = 2;
    st->nuse = 0;
    return FSP_OK;
}

static fsp_result parse_use(fspi_text *t, au_state *st, fsp_au_table *out, fsp_diag *diag)
{
    char id[FSP_AU_ID_MAX], l[FSP_AU_ID_MAX], r[FSP_AU_ID_MAX];
    int side, i;
    size_t n;
    fsp_real weight;
    fsp_result res;
    const char *at;
    if (st->mode != 2)
        return fspi_text_fail(t, diag, FSP_E_SYNTAX, "use", "outside an expression");
    at = next_word(t);
    if ((res = read_id(t, id, &side, "use", diag)) != FSP_OK)
        return res;
    n = strlen(id);
    if (find_id(st, id, n) < 0) {
        int defined = 0;
        if (side == 'B') {
            halves(id, n, l, r);
            defined = find_id(st, l, n + 1) >= 0 &&
                      find_id(st, r, n + 1) >= 0;
        }
        if (!defined) {
            t->lp = at;
            return fspi_text_fail(t, diag, FSP_E_UNKNOWN_NAME, "use",
                                 "AU %s is not defined (before this line)", id);
        }
    }
    at = next_word(t);
    if ((res = fspi_text_real(t, &weight, "use weight", diag)) != FSP_OK)
        return res;
    if (fabs(weight) > FSP_AU_MAX_INTENSITY) {
        t->lp = at;
        return fspi_text_fail(t, diag, FSP_E_RANGE, "use weight",
                              "%g is outside -%d..%d", weight, FSP_AU_MAX_INTENSITY,
                              FSP_AU_MAX_INTENSITY);
    }
    if ((res = fspi_text_line_end(t, "use", diag)) != FSP_OK)
        return res;
    for (i = 0; i < st->nuse; i++)
        if (!strcmp(st->uses[i], id))
            return fspi_text_fail(t, diag, FSP_E_DUPLICATE, "use",
                                 "AU %s is used twice in expression '%s'", id,
                                 st->exprs[st->nexpr - 1]);
    if (st->nuse >= FSP_EXPR_USE_MAX)
        return fspi_text_fail(t, diag, FSP_E_TOO_LARGE, "use",
                             "more than %d AUs in one expression", FSP_EXPR_USE_MAX);
    memcpy(st->uses[st->nuse], id, sizeof id);
    if (out) {
        fsp_expr *e = &out->expr[st->nexpr - 1];
        memcpy(e->use[st->nuse].id, id, sizeof id);
        e->use[st->nuse].weight = weight;
        e->nuse = st->nuse + 1;
    }
    st->nuse++;
    return FSP_OK;
}

static fsp_result parse(fsp_au_table *out, const char *buf, size_t len, au_state *st,
                        fsp_diag *diag)
{
    fspi_text t;
    fsp_result res;
    memset(st, 0, sizeof *st);
    fspi_text_init(&t, buf, len);
    if ((res = fspi_text_header(&t, "facespline-au", 1, diag)) != FSP_OK)
        return res;
    if (out)
        out->nau = out->nexpr = 0;
    while (fspi_text_next_line(&t)) {
        if (fspi_text_accept(&t, "cp"))
            res = parse_cp(&t, st, out, diag);
        else if (fspi_text_accept(&t, "au"))
            res = parse_au(&t, st, out, diag);
        else if (fspi_text_accept(&t, "use"))
            res = parse_use(&t, st, out, diag);
        else if (fspi_text_accept(&t, "expr"))
            res = parse_expr(&t, st, out, diag);
        else {
            const char *w;
            size_t n;
            fspi_text_word(&t, &w, &n);
            t.lp = w;
            res = fspi_text_fail(&t, diag, FSP_E_SYNTAX, "keyword",
                                "unknown keyword '%s' (au, cp, expr, use)", t.word);
        }
        if (res != FSP_OK)
            return res;
        if (out) {
            out->nau = st->nau;
            out->nexpr = st->nexpr;
        }
    }
    return FSP_OK;
}

fsp_result fsp_au_table_read(fsp_au_table *table, const char *buf, size_t len, fsp_diag *diag)
{
    au_state st;
    fsp_result res;
    assert(table && (buf || len == 0));
    if (!buf)
        buf = "";
    res = parse(NULL, buf, len, &st, diag);
    if (res != FSP_OK)
        return res;
    return parse(table, buf, len, &st, diag);
}

fsp_result fsp_au_table_write(const fsp_au_table *table, fsp_sink_fn sink, void *user)
{
    fspi_out o;
    int i, j;
    fspi_out_init(&o, sink, user);
    fspi_out_printf(&o, "facespline-au 1\n");
    for (i = 0; i < table->nau; i++) {
        const fsp_au *a = &table->au[i];
        fspi_out_printf(&o, "au %s %s\n", a->id, a->name);
        for (j = 0; j < a->ncp; j++) {
            fspi_out_printf(&o, "cp %d %d", a->cp[j].row, a->cp[j].col);
            fspi_out_real(&o, a->cp[j].d[0]);
            fspi_out_real(&o, a->cp[j].d[1]);
            fspi_out_real(&o, a->cp[j].d[2]);
            fspi_out_printf(&o, "\n");
        }
    }
    for (i = 0; i < table->nexpr; i++) {
        const fsp_expr *e = &table->expr[i];
        fspi_out_printf(&o, "expr %s\n", e->name);
        for (j = 0; j < e->nuse; j++) {
            fspi_out_printf(&o, "use %s", e->use[j].id);
            fspi_out_real(&o, e->use[j].weight);
            fspi_out_printf(&o, "\n");
        }
    }
    return fspi_out_finish(&o);
}

/* ---- lookup and weights ---- */

int fsp_au_find(const fsp_au_table *table, const char *id)
{
    int i;
    for (i = 0; i < table->nau; i++)
        if (!strcmp(table->au[i].id, id))
            return i;
    return -1;
}

int fsp_expr_find(const fsp_au_table *table, const char *name)
{
    int i;
    for (i = 0; i < table->nexpr; i++)
        if (!strcmp(table->expr[i].name, name))
            return i;
    return -1;
}

void fsp_au_weights_clear(fsp_au_weights *weights)
{
    int i;
    for (i = 0; i < FSP_AU_MAX; i++)
        weights->w[i] = 0.0;
}

/* The indices of the AUs an identifier stands for: one, or the two halves. */
static int resolve(const fsp_au_table *table, const char *id, size_t len, int idx[2])
{
    char buf[FSP_AU_ID_MAX], l[FSP_AU_ID_MAX], r[FSP_AU_ID_MAX];
    int side;
    if (len >= FSP_AU_ID_MAX)
        return 0;
    side = fsp_au_id_side(id, len);
    if (!side)
        return 0;
    memcpy(buf, id, len);
    buf[len] = '\0';
    idx[0] = fsp_au_find(table, buf);
    if (idx[0] >= 0)
        return 1;
    if (side != 'B')
        return 0;
    halves(id, len, l, r);
    idx[0] = fsp_au_find(table, l);
    idx[1] = fsp_au_find(table, r);
    return idx[0] >= 0 && idx[1] >= 0 ? 2 : 0;
}

fsp_result fsp_au_weights_add(fsp_au_weights *weights, const fsp_au_table *table,
                              const char *id, fsp_real weight)
{
    int idx[2], n, k;
    if (!isfinite(weight))
        return FSP_E_NOT_FINITE;
    if (fabs(weight) > FSP_AU_MAX_INTENSITY)
        return FSP_E_RANGE;
    n = resolve(table, id, strlen(id), idx);
    if (!n)
        return FSP_E_UNKNOWN_NAME;
    for (k = 0; k < n; k++)
        weights->w[idx[k]] += weight;
    return FSP_OK;
}

fsp_result fsp_au_weights_add_expr(fsp_au_weights *weights, const fsp_au_table *table,
                                   const char *name, fsp_real scale)
{
    fsp_au_weights tmp = *weights;
    int e = fsp_expr_find(table, name), j;
    fsp_result res;
    if (e < 0)
        return FSP_E_UNKNOWN_NAME;
    if (!isfinite(scale))
        return FSP_E_NOT_FINITE;
    for (j = 0; j < table->expr[e].nuse; j++) {
        res = fsp_au_weights_add(&tmp, table, table->expr[e].use[j].id,
                                 scale * table->expr[e].use[j].weight);
        if (res != FSP_OK)
            return res;
    }
    *weights = tmp;
    return FSP_OK;
}

#define FACS_STR2(x) #x
#define FACS_STR(x) FACS_STR2(x)

static fsp_result spec_fail(fsp_diag *diag, fsp_result r, size_t col, const char *fmt,
                            const char *w, size_t n)
{
    fspi_diag_fail(diag, r, 0, "au", fmt, (int)n, w);
    if (diag)
        diag->column = (int)col + 1;
    return r;
}

fsp_result fsp_au_weights_parse(fsp_au_weights *weights, const fsp_au_table *table,
                                const char *spec, size_t len, fsp_diag *diag)
{
    fsp_au_weights tmp = *weights;
    size_t i = 0;
    for (;;) {
        size_t s, e, eq;
        int idx[2], n, k;
        fsp_real w = 1.0;
        while (i < len && (spec[i] == ' ' || spec[i] == '\t'))
            i++;
        s = i;
        while (i < len && spec[i] != ',')
            i++;
        e = i;
        while (e > s && (spec[e - 1] == ' ' || spec[e - 1] == '\t'))
            e--;
        if (e == s)
            return spec_fail(diag, FSP_E_SYNTAX, s, "empty item in AU list '%.*s'", spec, len);
        for (eq = s; eq < e && spec[eq] != '='; eq++)
            ;
        n = resolve(table, spec + s, eq - s, idx);
        if (!n) {
            size_t idl = eq - s;
            int valid = idl < FSP_AU_ID_MAX && fsp_au_id_side(spec + s, idl);
            return spec_fail(diag, valid ? FSP_E_UNKNOWN_NAME : FSP_E_SYNTAX, s,
                             valid ? "AU %.*s is not in the table"
                                   : "'%.*s' is not an AU identifier",
                             spec + s, idl);
        }
        if (eq < e) {
            char num[64], *endp;
            size_t nl = e - eq - 1;
            if (nl == 0 || nl >= sizeof num)
                return spec_fail(diag, FSP_E_SYNTAX, eq + 1, "bad intensity in '%.*s'",
                                 spec + s, e - s);
            memcpy(num, spec + eq + 1, nl);
            num[nl] = '\0';
            w = strtod(num, &endp);
            if (endp != num + nl)
                return spec_fail(diag, FSP_E_SYNTAX, eq + 1, "intensity '%.*s' is not a number",
                                 spec + eq + 1, nl);
            if (!isfinite(w))
                return spec_fail(diag, FSP_E_NOT_FINITE, eq + 1, "intensity '%.*s' is not finite",
                                 spec + eq + 1, nl);
            if (fabs(w) > FSP_AU_MAX_INTENSITY)
                return spec_fail(diag, FSP_E_RANGE, eq + 1,
                                 "intensity '%.*s' is outside -" FACS_STR(FSP_AU_MAX_INTENSITY)
                                 ".." FACS_STR(FSP_AU_MAX_INTENSITY), spec + eq + 1, nl);
        }
        for (k = 0; k < n; k++)
            tmp.w[idx[k]] += w;
        if (i >= len)
            break;
        i++; /* the comma; an item must follow */
    }
    *weights = tmp;
    return FSP_OK;
}

/* ---- ARKit names: the one table ---- */

static const struct {
    const char *id, *arkit;
} arkit_names[] = {
    { "1", "browInnerUp" },
    { "2L", "browOuterUpLeft" }, { "2R", "browOuterUpRight" },
    { "4L", "browDownLeft" }, { "4R", "browDownRight" },
    { "5L", "eyeWideLeft" }, { "5R", "eyeWideRight" },
    { "6L", "cheekSquintLeft" }, { "6R", "cheekSquintRight" },
    { "7L", "eyeSquintLeft" }, { "7R", "eyeSquintRight" },
    { "9L", "noseSneerLeft" }, { "9R", "noseSneerRight" },
    { "10L", "mouthUpperUpLeft" }, { "10R", "mouthUpperUpRight" },
    { "12L", "mouthSmileLeft" }, { "12R", "mouthSmileRight" },
    { "15L", "mouthFrownLeft" }, { "15R", "mouthFrownRight" },
    { "17", "mouthShrugLower" },
    { "18", "mouthPucker" },
    { "20L", "mouthStretchLeft" }, { "20R", "mouthStretchRight" },
    { "22", "mouthFunnel" },
    { "24L", "mouthPressLeft" }, { "24R", "mouthPressRight" },
    { "26", "jawOpen" },
    { "45L", "eyeBlinkLeft" }, { "45R", "eyeBlinkRight" },
};

const char *fsp_au_arkit_name(const char *id)
{
    size_t i;
    for (i = 0; i < sizeof arkit_names / sizeof arkit_names[0]; i++)
        if (!strcmp(arkit_names[i].id, id))
            return arkit_names[i].arkit;
    return NULL;
}

/* ---- posing ---- */

fsp_result fsp_facs_frame(fsp_frame *frame, const fsp_mask *mask)
{
    /* a mask's coordinates are its grid's, and a grid's y is up (the head frame) */
    static const fsp_real up[3] = { 0, 1, 0 };
    fsp_real p[FSP_FEATURE_COUNT][3];
    const fsp_real (*cp)[3] = (const fsp_real (*)[3])p; /* C99: no implicit const here */
    fsp_mask_feature_points(mask, p);
    return fsp_frame_from_points_up(frame, cp, up);
}

fsp_result fsp_facs_displacement(fsp_real delta[FSP_MASK_ROWS][FSP_MASK_COLS][3],
                                 const fsp_mask *neutral, const fsp_au_table *table,
                                 const fsp_au_weights *weights)
{
    fsp_frame f;
    int a, j, k;
    fsp_result res = fsp_facs_frame(&f, neutral);
    if (res != FSP_OK)
        return res;
    for (a = 0; a < table->nau; a++)
        if (!isfinite(weights->w[a]))
            return FSP_E_NOT_FINITE;
    memset(delta, 0, sizeof(fsp_real) * FSP_MASK_CPS * 3);
    for (a = 0; a < table->nau; a++) {
        fsp_real w = weights->w[a];
        const fsp_au *au = &table->au[a];
        if (w == 0.0)
            continue;
        for (j = 0; j < au->ncp; j++) {
            fsp_real world[3];
            fsp_real *o = delta[au->cp[j].row][au->cp[j].col];
            fsp_frame_vector_to_world(&f, au->cp[j].d, world);
            for (k = 0; k < 3; k++)
                o[k] += w * world[k];
        }
    }
    return FSP_OK;
}

fsp_result fsp_facs_pose(fsp_mask *posed, const fsp_mask *neutral, const fsp_au_table *table,
                         const fsp_au_weights *weights)
{
    static const fsp_real zero[3] = { 0, 0, 0 };
    fsp_real delta[FSP_MASK_ROWS][FSP_MASK_COLS][3];
    unsigned char moved[FSP_MASK_ROWS][FSP_MASK_COLS];
    int r, c, k, a, j;
    fsp_result res = fsp_facs_displacement(delta, neutral, table, weights);
    if (res != FSP_OK)
        return res;
    memset(moved, 0, sizeof moved);
    for (a = 0; a < table->nau; a++)
        if (weights->w[a] != 0.0)
            for (j = 0; j < table->au[a].ncp; j++)
                if (memcmp(table->au[a].cp[j].d, zero, sizeof zero) != 0)
                    moved[table->au[a].cp[j].row][table->au[a].cp[j].col] = 1;
    if (posed != neutral)
        *posed = *neutral;
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++)
            if (moved[r][c])
                for (k = 0; k < 3; k++)
                    posed->cp[r][c][k] += delta[r][c][k];
    return FSP_OK;
}
