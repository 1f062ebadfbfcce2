/* tools/common/files.h — reading and writing the facespline formats from files, with
 * messages that name the file, line and field. Each returns 0 on success. */
#ifndef FSP_TOOL_FILES_H
#define FSP_TOOL_FILES_H

#include <stddef.h>

#include "facespline.h"
#include "tool.h"

/* A scan of rows x cols samples (or params for grids up to rows x cols) in one heap
 * block with its memory: release it with free(). NULL, with a message, when the size is
 * out of range or memory runs out. */
fsp_scan *tool_scan_new(int rows, int cols);
fsp_params *tool_params_new(int rows, int cols);

/* Reads a grid file into a new scan sized by its header (free() it); NULL, with a
 * message naming the file, line and field, on failure. */
fsp_scan *tool_load_scan(const char *path);
int tool_load_mask(fsp_mask *mask, const char *path);
/* tool_load_mask, refusing a control point value or overlay offset beyond a 32-bit float's
 * range (the file, line and field named): a mask made from it could be neither exported
 * nor drawn. */
int tool_load_mask_float(fsp_mask *mask, const char *path);
int tool_load_landmarks(fsp_landmarks *lm, const char *path);
/* A registration template (`facespline-template 1`), errors reported naming the file. */
int tool_load_template(fsp_template *t, const char *path);

/* Each save checks first that every value is finite (readers refuse inf and nan): an error
 * names the first one that is not, and nothing is written. */
int tool_save_scan(const fsp_scan *scan, const char *path);
int tool_save_mask(const fsp_mask *mask, const char *path);
int tool_save_landmarks(const fsp_landmarks *lm, const char *path);
/* A texture's relative path `name`, which names the image from the folder of the file
 * `from` (NULL: from the current folder), rewritten into out (cap bytes) to name the same
 * image from the folder of the file `to` (a mask about to be written); an absolute name is
 * copied. The image need not exist, its folder must. 0, or -1 with a message. */
int tool_texture_from(char *out, size_t cap, const char *name, const char *from, const char *to);
/* Saves a mask read from the file `from` as `path`: a relative texture path (relative to
 * the mask file) is rewritten to name the same image from path's folder. */
int tool_save_mask_from(const fsp_mask *mask, const char *path, const char *from);

/* The checks of the saves alone: 0, or -1 with a message naming the value and path. */
int tool_check_scan_finite(const fsp_scan *scan, const char *path);
int tool_check_mask_finite(const fsp_mask *mask, const char *path);

/* Writes through `write` into a temporary file beside `path` and renames it. */
typedef fsp_result (*tool_writer_fn)(const void *obj, fsp_sink_fn sink, void *user);
int tool_save(const char *path, tool_writer_fn write, const void *obj);
/* The same, up to the commit: the temporary is written and left open in o, for
 * tool_out_commit_all with the run's other outputs (0, or -1 with o aborted). */
int tool_save_begin(tool_out *o, const char *path, tool_writer_fn write, const void *obj);

/* The built-in synthetic face (200 x 200) fitted pinned with the default trims and no
 * error figures: the mask the benchmarks time. 0, or -1 after a message. */
int tool_synth_mask(fsp_mask *mask);
/* The same, then `refined` = that mask with the overlays of `refine` fitted to the same
 * samples (fsp_refine_fit); `mask` may be NULL. 0, or -1 after a message. */
int tool_synth_mask_refined(fsp_mask *mask, fsp_mask *refined, const fsp_refine_desc *refine);

#endif
