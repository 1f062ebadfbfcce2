/* tools/cmd_render.c — facerender render and animate: their usage, arguments and the
 * job they run (tools/render_job.c draws and writes, tools/render_frames.c runs the frames
 * of animate). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "files.h"
#include "render_job.h"
#include "tool.h"

/* ---- the commands ------------------------------------------------------------------- */

static void dir_of(char *out, size_t cap, const char *path)
{
    const char *s = strrchr(path, '/');
    size_t n = s ? (size_t)(s - path) : 0;
    if (n >= cap)
        n = cap - 1;
    memcpy(out, path, n);
    out[n] = '\0';
}

static void render_usage(FILE *f)
{
    fprintf(f, "usage: facerender render MASK.fsm -o FACE.png|FACE.exr [OPTIONS]\n\noptions:\n");
    render_opts_help(f);
}

static void animate_usage(FILE *f)
{
    fprintf(f, "usage: facerender animate MASK.fsm SEQ.fsq -o frames/face_%%04d.png [OPTIONS]\n\n"
               "options (and every option of render):\n"
               "  --frames A:B          render frames A..B only (0-based, inclusive)\n"
               "  --exr                 write OpenEXR frames (a .png pattern becomes .exr)\n");
    render_opts_help(f);
}

static int load_base(fsp_mask *m, const char *path)
{
    return tool_load_mask(m, path);
}

int cmd_render(int argc, char **argv)
{
    render_opts o;
    render_job *j;
    fsp_mask *base;
    const char *mask_path = NULL;
    char dir[4096];
    int i, rc;
    render_opts_init(&o);
    for (i = 1; i < argc; i++) {
        int k;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            render_usage(stdout);
            return TOOL_EXIT_OK;
        }
        k = render_opts_parse(&o, argc, argv, &i);
        if (k < 0)
            return TOOL_EXIT_USAGE;
        if (k > 0)
            continue;
        if (argv[i][0] == '-' || mask_path) {
            tool_error("render: unexpected argument '%s'", argv[i]);
            render_usage(stderr);
            return TOOL_EXIT_USAGE;
        }
        mask_path = argv[i];
    }
    if (!mask_path) {
        render_usage(stderr);
        return TOOL_EXIT_USAGE;
    }
    if (o.frames || o.exr) {
        tool_error("render: --frames and --exr are options of animate");
        return TOOL_EXIT_USAGE;
    }
    if (!o.out) {
        tool_error("render: no output: give -o PATH");
        return TOOL_EXIT_USAGE;
    }
    if (render_out_kind(o.out, o.depth, NULL))
        return TOOL_EXIT_USAGE;
    {
        const char *outs[1], *ins[4];
        outs[0] = o.out;
        ins[0] = mask_path;
        ins[1] = o.texture;
        ins[2] = o.scan;
        ins[3] = o.pose.table;
        if ((rc = tool_check_files(outs, 1, ins, 4)) != 0)
            return rc;
    }
    base = malloc(sizeof *base);
    j = malloc(sizeof *j);
    if (!base || !j) {
        free(base);
        free(j);
        tool_error("out of memory");
        return TOOL_EXIT_FAIL;
    }
    dir_of(dir, sizeof dir, mask_path);
    rc = load_base(base, mask_path) || render_job_init(j, &o, base, dir);
    if (!rc) {
        rc = render_job_still(j);
        render_job_free(j);
    }
    free(base);
    free(j);
    return rc ? TOOL_EXIT_FAIL : TOOL_EXIT_OK;
}

int cmd_animate(int argc, char **argv)
{
    render_opts o;
    render_job *j;
    fsp_mask *base;
    render_seq *seq = NULL;
    const char *mask_path = NULL, *seq_path = NULL;
    char dir[4096], pattern[4096];
    int i, rc, first = 0, last = -1, frames;
    render_opts_init(&o);
    for (i = 1; i < argc; i++) {
        int k;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            animate_usage(stdout);
            return TOOL_EXIT_OK;
        }
        k = render_opts_parse(&o, argc, argv, &i);
        if (k < 0)
            return TOOL_EXIT_USAGE;
        if (k > 0)
            continue;
        if (argv[i][0] == '-' || (mask_path && seq_path)) {
            tool_error("animate: unexpected argument '%s'", argv[i]);
            animate_usage(stderr);
            return TOOL_EXIT_USAGE;
        }
        if (!mask_path)
            mask_path = argv[i];
        else
            seq_path = argv[i];
    }
    if (!seq_path || !o.out) {
        animate_usage(stderr);
        return TOOL_EXIT_USAGE;
    }
    if (strlen(o.out) + 8 >= sizeof pattern) {
        tool_error("%s: name too long", o.out);
        return TOOL_EXIT_USAGE;
    }
    strcpy(pattern, o.out);
    if (o.exr) {
        size_t n = strlen(pattern);
        if (render_ends_with(pattern, ".png"))
            strcpy(pattern + n - 4, ".exr");
        else if (!render_ends_with(pattern, ".exr"))
            strcat(pattern, ".exr");
    }
    o.out = pattern;
    if (render_pattern_check(pattern) || render_out_kind(pattern, o.depth, NULL))
        return TOOL_EXIT_USAGE;
    {
        /* The frames' folder, when the pattern does not number it, and every input. */
        const char *ins[5], *slash = strrchr(pattern, '/');
        ins[0] = mask_path;
        ins[1] = seq_path;
        ins[2] = o.texture;
        ins[3] = o.scan;
        ins[4] = o.pose.table;
        if ((rc = tool_check_files(NULL, 0, ins, 5)) != 0)
            return rc;
        if ((!slash || !memchr(pattern, '%', (size_t)(slash - pattern))) &&
            (rc = tool_check_output(pattern)) != 0)
            return rc;
    }
    if (o.frames) {
        char buf[64], *colon;
        long a, b;
        if (strlen(o.frames) >= sizeof buf || !(colon = strchr(strcpy(buf, o.frames), ':'))) {
            tool_error("--frames: '%s': expected A:B", o.frames);
            return TOOL_EXIT_USAGE;
        }
        *colon = '\0';
        if (tool_parse_int(buf, 0, 100000000, &a) || tool_parse_int(colon + 1, 0, 100000000, &b) ||
            b < a) {
            tool_error("--frames: '%s': expected A:B with 0 <= A <= B", o.frames);
            return TOOL_EXIT_USAGE;
        }
        first = (int)a;
        last = (int)b;
    }
    base = malloc(sizeof *base);
    j = malloc(sizeof *j);
    if (!base || !j) {
        free(base);
        free(j);
        tool_error("out of memory");
        return TOOL_EXIT_FAIL;
    }
    dir_of(dir, sizeof dir, mask_path);
    rc = load_base(base, mask_path);
    if (!rc) {
        seq = render_seq_open(seq_path, base, o.pose.table);
        rc = seq ? 0 : -1;
    }
    if (!rc) {
        frames = render_seq_frames(seq);
        if (last < 0 || last >= frames)
            last = frames - 1; /* a scheduler's last chunk may overshoot the end */
        if (first > last) {
            tool_error("--frames: %s: the sequence has frames 0:%d", o.frames, frames - 1);
            rc = -1;
        }
    }
    if (!rc)
        rc = render_job_init(j, &o, base, dir);
    if (!rc) {
        rc = render_job_animate(j, seq, first, last);
        render_job_free(j);
    }
    if (seq)
        render_seq_close(seq);
    free(base);
    free(j);
    return rc ? TOOL_EXIT_FAIL : TOOL_EXIT_OK;
}
