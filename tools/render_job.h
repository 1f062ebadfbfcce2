/* tools/render_job.h — what `render`, `animate` and `demo` share: the options of a
 * picture, loading what they name, and drawing and writing stills (render_job.c) and frame
 * sequences (render_frames.c). */
#ifndef FSP_RENDER_JOB_H
#define FSP_RENDER_JOB_H

#include "facespline.h"
#include "facespline/render.h"
#include "render_pose.h"
#include "tool.h"

typedef struct render_opts {
    const char *out;            /* -o */
    render_pose_spec pose;      /* --expr, --au */
    const char *view;           /* --view (NULL: front unless --yaw/--pitch) */
    double yaw, pitch;          /* --yaw, --pitch (degrees) */
    int width, height;          /* --size WxH */
    int samples;                /* --samples */
    int nu, nw;                 /* --tess NUxNW */
    int no_holes, net;          /* --no-holes, --net */
    const char *texture;        /* --texture IMG */
    int no_texture;             /* --no-texture */
    const char *scan;           /* --scan SCAN.fsg */
    float background[4];        /* --background RRGGBBAA */
    int depth;                  /* --depth 8|16 */
    int compression;            /* --compression 0..9 */
    int exr;                    /* --exr (animate) */
    const char *frames;         /* --frames A:B (animate) */
    int quiet, timing;          /* --quiet, --timing */
    int no_overlap;             /* --no-overlap: encode in turn, not beside drawing */
} render_opts;

void render_opts_init(render_opts *o);
/* Consumes the option at argv[*i] (and its value), advancing *i. Returns 1 when it was a
 * render option, 0 when it is not one, -1 after printing an error (bad value: exit 1). */
int render_opts_parse(render_opts *o, int argc, char **argv, int *i);
/* The options text for --help. */
void render_opts_help(FILE *f);

/* Everything loaded for a run: the unposed mask, its camera, texture and scan. */
typedef struct render_job {
    render_opts o;
    fsp_mask base;
    fsp_camera camera;
    unsigned char *tex;
    int tex_w, tex_h;
    fsp_scan *scan;
    fsp_renderer *r;
    fsp_pixel_kind kind;
} render_job;

/* Takes `base` (already read), checks the options, loads texture and scan (relative
 * texture names of the mask are resolved against mask_dir, which may be NULL), frames the
 * camera on the unposed mask and makes the renderer. Returns 0 or prints and returns -1. */
int render_job_init(render_job *j, const render_opts *o, const fsp_mask *base,
                    const char *mask_dir);
/* Uses this RGBA texture (copied) instead of the one the options name. */
int render_job_set_texture(render_job *j, const unsigned char *rgba, int w, int h);
void render_job_free(render_job *j);

/* Draws `posed` into img (allocated here; free img->rgba and img->z). 0 or -1. */
int render_job_draw(render_job *j, const fsp_mask *posed, int scan_only, fsp_image *img,
                    fsp_render_times *t);
/* Writes img to path as PNG or EXR (by the image kind), through a temporary file. */
int render_write_image(const char *path, const fsp_image *img, int compression);
/* Renders one still of the pose in the options to j->o.out. */
int render_job_still(render_job *j);
/* Renders frames [first, last] of seq into the printf-like pattern j->o.out. */
int render_job_animate(render_job *j, const render_seq *seq, int first, int last);

/* ---- between render_job.c, render_frames.c and cmd_render.c ---- */

/* 1 when s ends in suffix, whatever the case (.PNG, .Exr). */
int render_ends_with(const char *s, const char *suffix);
/* The pixel kind an output name asks for (.png: U8, or U16 with depth 16; .exr: F32);
 * kind may be NULL. 0, or -1 (printed) for another name. */
int render_out_kind(const char *out, int depth, fsp_pixel_kind *kind);
/* 0 when pattern holds exactly one %d conversion (flags 0 and a width up to 64) and only
 * %% otherwise; -1 (printed) when not. */
int render_pattern_check(const char *pattern);

/* An image of w x h of `kind` (rgba, and z for FSP_PIXEL_F32) in malloc'ed memory. 0 or -1
 * (printed). */
int render_image_alloc(fsp_image *img, int w, int h, fsp_pixel_kind kind);
/* Draws `posed` into img, already allocated at the job's size and kind. 0 or -1. */
int render_job_draw_into(render_job *j, const fsp_mask *posed, int scan_only, fsp_image *img,
                         fsp_render_times *t);
/* Encodes img as PNG or EXR (by the image kind) into m (emptied first); path is for the
 * message. 0 or -1 (printed). */
int render_encode(tool_membuf *m, const fsp_image *img, int compression, const char *path);
/* Writes m to path through a temporary file. 0 or -1 (printed). */
int render_write_file(const char *path, const tool_membuf *m);

#endif
