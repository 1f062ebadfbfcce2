/* tools/render_pose.c — ADAPTER: the single place where the rendering commands (render,
 * animate, demo) call the FACS module (include/facespline/facs.h, anim.h). See
 * render_pose.h. The AU table is the built-in one or --au-table FILE; --expr and --au go
 * through fsp_au_weights_add_expr / fsp_au_weights_parse, sequences through fsp_seq_read /
 * fsp_seq_sample, posing through fsp_facs_pose. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "facespline/anim.h"
#include "facespline/facs.h"
#include "render_pose.h"
#include "tool.h"

const char *const render_pose_emotions[] = { "neutral", "friendly", "angry", "sad", NULL };

static fsp_au_table table;
static char table_path[4096];
static int table_state; /* 0 not loaded, 1 loaded, -1 failed */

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
        char *buf = tool_read_file_max(path, &len, TOOL_MAX_SMALL_FILE);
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
    buf = tool_read_file_max(path, &len, TOOL_MAX_SMALL_FILE);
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
