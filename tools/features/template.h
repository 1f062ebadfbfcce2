/* tools/features/template.h — the registration template for facerender: the glue fit and
 * au learn share for --param registered, which loads a `facespline-template 1` file
 * (tool_load_template, facespline-formats(5)) once per process. */
#ifndef FSP_TEMPLATE_H
#define FSP_TEMPLATE_H

#include "facespline.h"

/* The registered parameters of `scan` (fsp_param_register with the template in
 * TEMPLATE_PATH, loaded once per process, and desc), reporting a failure against
 * `what` (the scan's or landmarks' file); *rep gets the registration's figures.
 * 0 on success. */
int tool_param_registered(fsp_params *params, const fsp_scan *scan, const fsp_landmarks *lm,
                          const char *template_path, const fsp_register_desc *desc,
                          fsp_register_report *rep, const char *what);

#endif
