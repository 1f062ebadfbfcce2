/* tools/features/template.h — the registration template for facerender: the glue fit,
 * eval and au learn share for --param registered (their default for pinned fits), which
 * loads a `facespline-template 1` file (tool_load_template, facespline-formats(5)) or the
 * built-in one once per process. */
#ifndef FSP_TEMPLATE_H
#define FSP_TEMPLATE_H

#include <stddef.h>

#include "facespline.h"

/* What the built-in template is called in messages and JSON: the bytes of the tree's
 * data/share/ict.fst (the ICT-FaceKit generic head), compiled in by the build. */
extern const char tool_template_builtin[];

/* The registered parameters of `scan` (fsp_param_register with the template in
 * TEMPLATE_PATH, or the built-in one when it is NULL, loaded once per process, and desc);
 * *rep gets the registration's figures. 0 on success. A template that cannot be read is
 * reported (naming the file, or the built-in) and gives -1. When the registration itself
 * refuses this head (a point far from any skin, a degenerate frame, too few nodes matched,
 * singular equations): with `note` NULL it is reported against `what` (the scan's or
 * landmarks' file) and gives -1; with `note` it is described in note[0..note_size) and
 * gives 1, nothing printed, so that the caller can fall back to pinned parameters.
 * `params` is untouched unless 0 is returned. */
int tool_param_registered(fsp_params *params, const fsp_scan *scan, const fsp_landmarks *lm,
                          const char *template_path, const fsp_register_desc *desc,
                          fsp_register_report *rep, const char *what, char *note, size_t note_size);

#endif
