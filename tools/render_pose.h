/* tools/render_pose.h — the one seam between the rendering commands (render, animate,
 * demo) and the FACS module. The commands never pose a mask themselves: they ask this
 * interface for the posed mask of a picture or of frame n of a sequence, and draw it.
 *
 * tools/render_pose.c implements it with the facs module (fsp_au_table, expressions,
 * facespline-seq sequences). */
#ifndef FSP_RENDER_POSE_H
#define FSP_RENDER_POSE_H

#include "facespline.h"

/* A pose as given on the command line: an expression name and/or "ID=W,ID=W" AU weights
 * (either may be NULL). Applied on top of a sequence's pose in `animate`. */
typedef struct render_pose_spec {
    const char *expr;
    const char *au;
    const char *table;   /* --au-table FILE; NULL: the built-in table */
} render_pose_spec;

/* Checks spec and poses `base` into `out`. Returns 0, or prints a message naming the
 * problem ("unknown expression 'x'") and returns -1. */
int render_pose_apply(fsp_mask *out, const fsp_mask *base, const render_pose_spec *spec);

/* The paper's four expressions (Fig. 7), neutral first; NULL-terminated. */
extern const char *const render_pose_emotions[];

/* The names of the expressions the AU table defines (table_file NULL: the built-in one),
 * at most max; returns how many, or -1 after printing an error. */
int render_pose_expressions(const char **names, int max, const char *table_file);

/* An animation read from a `facespline-seq 1` file. */
typedef struct render_seq render_seq;

/* Reads and checks the whole sequence (every expression and AU it names), so a bad
 * sequence fails before any frame is drawn. Prints "PATH:LINE: ..." and returns NULL on
 * failure. */
render_seq *render_seq_open(const char *path, const fsp_mask *base, const char *table_file);
/* The number of frames (floor(duration * fps) + 1: frame f is at f / fps) and the rate. */
int render_seq_frames(const render_seq *s);
int render_seq_fps(const render_seq *s);
/* The posed mask of frame n (0-based), with `extra` (may be NULL) on top. A pure function
 * of (sequence, base, n, extra): frames can be rendered in any order, on any machine.
 * Returns 0, or prints and returns -1. */
int render_seq_pose(const render_seq *s, int n, const render_pose_spec *extra, fsp_mask *out);
void render_seq_close(render_seq *s);

#endif
