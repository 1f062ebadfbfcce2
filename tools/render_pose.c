/* tools/render_pose.c — ADAPTER: the single place where the rendering commands call the
 * FACS module. See render_pose.h.
 *
 * TEMPORARY BEHAVIOUR (until the facs module is merged into main): only the neutral pose.
 * `--expr neutral` is accepted; any other --expr or --au is the error "needs the facs
 * module"; a sequence is read far enough to know its frame count and is accepted only when
 * every key is `neutral`.
 *
 * To hook facs in (the integrator):
 *   render_pose_available   return 1.
 *   render_pose_apply       load the AU table (the built-in one, or the file the facs
 *                           module uses by default), resolve spec->expr / spec->au to AU
 *                           weights (unknown names: print "unknown expression 'NAME'",
 *                           return -1) and pose: out = base moved by the weighted AUs.
 *   render_seq_open         parse the file with the facs/anim sequence reader, check
 *                           every expression it names against the AU table, keep it.
 *   render_seq_frames/fps   from the parsed sequence.
 *   render_seq_pose         sample the sequence at frame n (time n / fps), add `extra`'s
 *                           weights, pose base into out.
 * Nothing outside this file needs to change. */
#include <stdlib.h>
#include <string.h>

#include "render_pose.h"
#include "tool.h"

const char *const render_pose_emotions[] = { "neutral", "friendly", "angry", "sad", NULL };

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

struct render_seq {
    int fps;
    double duration;
    fsp_mask base;
};

render_seq *render_seq_open(const char *path, const fsp_mask *base)
{
    size_t len, pos = 0;
    char *buf = tool_read_file(path, &len);
    render_seq *s;
    int line = 0, nkeys = 0, magic = 0;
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
            if (strcmp(l, "facespline-seq 1") != 0) {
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
            if (sscanf(l, "key %lf %63s", &t, name) != 2 || !(t >= 0 && t <= 36000)) {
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
    return (int)(s->duration * s->fps + 0.5) + 1;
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
