/* tools/render_pose.c — ADAPTER: the single place where the rendering commands (render,
 * animate, demo) call the FACS module. See render_pose.h.
 *
 * Two implementations, chosen at compile time by whether the facs module's headers are in
 * the tree (__has_include, which GCC and Clang offer in every -std mode):
 *
 *   with include/facespline/facs.h and anim.h (after the facs branch is merged): the AU
 *   table (built-in, or --au-table FILE), --expr / --au through fsp_au_weights_add_expr /
 *   fsp_au_weights_parse, sequences through fsp_seq_read / fsp_seq_sample, posing through
 *   fsp_facs_pose. Nothing needs to change for it to be used.
 *
 *   without them (the branch `render` on its own): the neutral pose only. `--expr neutral`
 *   works; any other --expr or --au is the error "needs the facs module"; a sequence is
 *   read far enough to know its frame count and is accepted only when every key is
 *   `neutral`. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "render_pose.h"
#include "tool.h"

#if defined(__has_include)
#if __has_include("facespline/facs.h") && __has_include("facespline/anim.h")
#define RENDER_POSE_FACS 1
#endif
#endif

const char *const render_pose_emotions[] = { "neutral", "friendly", "angry", "sad", NULL };

#ifdef RENDER_POSE_FACS

#include "facespline/anim.h"
#include "facespline/facs.h"

static fsp_au_table table;
static char table_path[4096];
static int table_state; /* 0 not loaded, 1 loaded, -1 failed */

int render_pose_available(void)
{
    return 1;
}

static int load_table(const char *path)
{
    const char *want = path ? path : "";
    fsp_result r;
    fsp_diag diag;
    if (table_state != 0 && !strcmp(table_path, want))
        return table_state > 0 ? 0 : -1;
    snprintf(table_path, sizeof table_path, "%s", want);
    memset(&diag, 0, sizeof diag);
    if (path) {
        size_t len;
        char *buf = tool_read_file(path, &len);
        r = buf ? fsp_au_table_read(&table, buf, len, &diag) : FSP_E_IO;
        free(buf);
        if (r != FSP_OK && r != FSP_E_IO)
            tool_report(path, r, &diag);
    } else {
        r = fsp_au_table_default(&table);
        if (r != FSP_OK)
            tool_report("built-in AU table", r, &diag);
    }
    table_state = r == FSP_OK ? 1 : -1;
    return r == FSP_OK ? 0 : -1;
}

/* Adds the expression and AU list of spec to w. */
static int add_spec(fsp_au_weights *w, const render_pose_spec *spec)
{
    fsp_diag diag;
    fsp_result r;
    if (!spec)
        return 0;
    if (spec->expr && spec->expr[0]) {
        r = fsp_au_weights_add_expr(w, &table, spec->expr, 1.0);
        if (r != FSP_OK) {
            tool_error("--expr: unknown expression '%s' (%s)", spec->expr, fsp_result_string(r));
            return -1;
        }
    }
    if (spec->au && spec->au[0]) {
        memset(&diag, 0, sizeof diag);
        r = fsp_au_weights_parse(w, &table, spec->au, strlen(spec->au), &diag);
        if (r != FSP_OK) {
            tool_error("--au: '%s': %s (%s)", spec->au, diag.message[0] ? diag.message : "bad list",
                       fsp_result_string(r));
            return -1;
        }
    }
    return 0;
}

static int pose(fsp_mask *out, const fsp_mask *base, const fsp_au_weights *w)
{
    fsp_result r = fsp_facs_pose(out, base, &table, w);
    if (r != FSP_OK) {
        tool_error("pose: %s", fsp_result_string(r));
        return -1;
    }
    return 0;
}

int render_pose_apply(fsp_mask *out, const fsp_mask *base, const render_pose_spec *spec)
{
    fsp_au_weights w;
    if (load_table(spec ? spec->table : NULL))
        return -1;
    fsp_au_weights_clear(&w);
    if (add_spec(&w, spec))
        return -1;
    return pose(out, base, &w);
}

int render_pose_expressions(const char **names, int max, const char *table_file)
{
    int i, n = 0;
    if (load_table(table_file))
        return -1;
    for (i = 0; i < table.nexpr && n < max; i++)
        names[n++] = table.expr[i].name;
    return n;
}

struct render_seq {
    fsp_seq seq;
    fsp_mask base;
};

render_seq *render_seq_open(const char *path, const fsp_mask *base, const char *table_file)
{
    size_t len;
    char *buf;
    render_seq *s;
    fsp_diag diag;
    fsp_result r;
    if (load_table(table_file))
        return NULL;
    buf = tool_read_file(path, &len);
    if (!buf)
        return NULL;
    s = malloc(sizeof *s);
    if (!s) {
        free(buf);
        tool_error("%s: out of memory", path);
        return NULL;
    }
    memset(&diag, 0, sizeof diag);
    r = fsp_seq_read(&s->seq, buf, len, &table, &diag);
    free(buf);
    if (r != FSP_OK) {
        tool_report(path, r, &diag);
        free(s);
        return NULL;
    }
    s->base = *base;
    return s;
}

int render_seq_frames(const render_seq *s)
{
    return fsp_seq_frame_count(&s->seq);
}

int render_seq_fps(const render_seq *s)
{
    return s->seq.fps;
}

int render_seq_pose(const render_seq *s, int n, const render_pose_spec *extra, fsp_mask *out)
{
    fsp_au_weights w;
    fsp_seq_sample(&w, &s->seq, n);
    if (add_spec(&w, extra))
        return -1;
    return pose(out, &s->base, &w);
}

void render_seq_close(render_seq *s)
{
    free(s);
}

#else /* the neutral pose only, until the facs module is merged */

int render_pose_available(void)
{
    return 0;
}

static int spec_is_neutral(const render_pose_spec *spec, const char *what)
{
    if (!spec)
        return 1;
    if (spec->au && spec->au[0]) {
        tool_error("%s: --au needs the facs module (not built into this facerender yet)", what);
        return 0;
    }
    if (spec->expr && strcmp(spec->expr, "neutral") != 0) {
        tool_error("%s: --expr %s needs the facs module (not built into this facerender yet; "
                   "only 'neutral' is available)", what, spec->expr);
        return 0;
    }
    return 1;
}

int render_pose_apply(fsp_mask *out, const fsp_mask *base, const render_pose_spec *spec)
{
    if (!spec_is_neutral(spec, "pose"))
        return -1;
    *out = *base;
    return 0;
}

int render_pose_expressions(const char **names, int max, const char *table_file)
{
    (void)table_file;
    if (max < 1)
        return 0;
    names[0] = "neutral";
    return 1;
}

struct render_seq {
    int fps;
    double duration;
    fsp_mask base;
};

render_seq *render_seq_open(const char *path, const fsp_mask *base, const char *table_file)
{
    size_t len, pos = 0;
    char *buf;
    render_seq *s;
    int line = 0, nkeys = 0, magic = 0;
    (void)table_file;
    buf = tool_read_file(path, &len);
    if (!buf)
        return NULL;
    s = calloc(1, sizeof *s);
    if (!s) {
        free(buf);
        tool_error("%s: out of memory", path);
        return NULL;
    }
    while (pos < len) {
        char *l = buf + pos, *e = memchr(l, '\n', len - pos), *h, word[64], name[64];
        double t;
        int fps;
        size_t n = e ? (size_t)(e - l) : len - pos;
        pos += n + 1;
        l[n] = '\0';
        line++;
        if (n > 0 && l[n - 1] == '\r')
            l[n - 1] = '\0';
        if ((h = strchr(l, '#')) != NULL)
            *h = '\0';
        if (sscanf(l, "%63s", word) != 1)
            continue;
        if (!magic) {
            if (strcmp(word, "facespline-seq") != 0 || sscanf(l, "%*s %d", &fps) != 1 ||
                fps != 1) {
                tool_error("%s:%d: expected 'facespline-seq 1'", path, line);
                goto fail;
            }
            magic = 1;
        } else if (!strcmp(word, "fps")) {
            if (sscanf(l, "fps %d", &fps) != 1 || fps < 1 || fps > 1000) {
                tool_error("%s:%d: fps: expected an integer 1..1000", path, line);
                goto fail;
            }
            s->fps = fps;
        } else if (!strcmp(word, "key")) {
            if (sscanf(l, "key %lf %63s", &t, name) != 2 || !(t >= 0 && t <= 86400)) {
                tool_error("%s:%d: key: expected 'key TIME EXPR [EASE]'", path, line);
                goto fail;
            }
            if (strcmp(name, "neutral") != 0) {
                tool_error("%s:%d: key: expression '%s': needs the facs module (not built into "
                           "this facerender yet; only 'neutral' is available)", path, line, name);
                goto fail;
            }
            if (t > s->duration)
                s->duration = t;
            nkeys++;
        } else {
            tool_error("%s:%d: unknown entry '%s'", path, line, word);
            goto fail;
        }
    }
    if (!magic || !s->fps || !nkeys) {
        tool_error("%s: %s", path, !magic ? "empty file" : !s->fps ? "no fps line" : "no key");
        goto fail;
    }
    free(buf);
    s->base = *base;
    return s;
fail:
    free(buf);
    free(s);
    return NULL;
}

int render_seq_frames(const render_seq *s)
{
    /* As the facs module counts: floor(duration * fps) + 1. */
    return (int)floor(s->duration * s->fps + 1e-9) + 1;
}

int render_seq_fps(const render_seq *s)
{
    return s->fps;
}

int render_seq_pose(const render_seq *s, int n, const render_pose_spec *extra, fsp_mask *out)
{
    if (n < 0 || n >= render_seq_frames(s))
        return -1;
    return render_pose_apply(out, &s->base, extra);
}

void render_seq_close(render_seq *s)
{
    free(s);
}

#endif
