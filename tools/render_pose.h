/* tools/render_pose.h — the one seam between the rendering commands (render, animate,
 * demo) and the FACS module. The commands never pose a mask themselves: they ask this
 * interface for the posed mask of a picture or of frame n of a sequence, and draw it.
 *
 * tools/render_pose.c implements it. Until the facs module (fsp_au_table, expressions,
 * facespline-seq sequences) is merged, it knows the neutral pose only: --expr neutral and
 * sequences whose keys are all "neutral" work, anything else is an explicit error. Hooking
 * facs in means rewriting render_pose.c only (see the comments there). */
#ifndef FSP_RENDER_POSE_H
#define FSP_RENDER_POSE_H

#include "facespline.h"

/* A pose as given on the command line: an expression name and/or "ID=W,ID=W" AU weights
 * (either may be NULL). Applied on top of a sequence's pose in `animate`. */
typedef struct render_pose_spec {
    const char *expr;
    const char *au;
} render_pose_spec;

/* 1 when the FACS module is built in (expressions beyond neutral can be posed). */
int render_pose_available(void);

/* Checks spec and poses `base` into `out`. Returns 0, or prints a message naming the
 * problem ("unknown expression 'x'", "--expr needs the facs module") and returns -1. */
int render_pose_apply(fsp_mask *out, const fsp_mask *base, const render_pose_spec *spec);

/* The emotion prototypes the demo renders, neutral first; NULL-terminated. */
extern const char *const render_pose_emotions[];

/* An animation read from a `facespline-seq 1` file. */
typedef struct render_seq render_seq;

/* Reads and checks the whole sequence (every expression and AU it names), so a bad
 * sequence fails before any frame is drawn. Prints "PATH:LINE: ..." and returns NULL on
 * failure. */
render_seq *render_seq_open(const char *path, const fsp_mask *base);
/* The number of frames (duration * fps + 1: the last key is a frame) and the rate. */
int render_seq_frames(const render_seq *s);
int render_seq_fps(const render_seq *s);
/* The posed mask of frame n (0-based), with `extra` (may be NULL) on top. A pure function
 * of (sequence, base, n, extra): frames can be rendered in any order, on any machine.
 * Returns 0, or prints and returns -1. */
int render_seq_pose(const render_seq *s, int n, const render_pose_spec *extra, fsp_mask *out);
void render_seq_close(render_seq *s);

#endif
