/* tools/fit_refine.h — `fit --refine`: the options, the overlay fit after the base fit,
 * and its lines in the report. */
#ifndef FIT_REFINE_H
#define FIT_REFINE_H

#include "facespline.h"

typedef struct fit_refine_opts {
    int given;        /* --refine was given */
    int regions;      /* FSP_REFINE_MOUTH | FSP_REFINE_EYES; 0: none */
    int levels;       /* 1..FSP_REFINE_MAX_LEVEL */
    int levels_given;
} fit_refine_opts;

/* Parses --refine / --levels at argv[*i] (advancing *i past a value). Returns 1 when the
 * option was one of them, 0 when it was not, -1 after a usage error (printed). */
int fit_refine_option(fit_refine_opts *o, int argc, char **argv, int *i);

/* The defaults after all options: mesh input mouth,eyes at FIT_REFINE_MESH_LEVELS, grids
 * none (see the definition). -1 after a usage error (printed). */
int fit_refine_defaults(fit_refine_opts *o, int mesh);

/* Fits the overlays to the scan after the base fit; 0, or -1 after an error (printed,
 * naming `name`). */
int fit_refine_run(const fit_refine_opts *o, fsp_mask *mask, const fsp_scan *scan,
                   const fsp_params *params, const char *name);

/* The report's refine lines: JSON (", \"refine\": {...}") or text, with `base`, the
 * base fit's error figures before the overlays (NULL: none). Nothing when no overlays
 * were fitted. */
void fit_refine_print(int json, const fsp_fit_errors *base);

#endif
