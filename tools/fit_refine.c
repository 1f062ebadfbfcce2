/* tools/fit_refine.c — `fit --refine`: the options, the overlay fit after the base fit,
 * and its lines in the report (the fit itself is fsp_refine_fit). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fit_refine.h"
#include "tool.h"

/* The default for mesh input: both regions at two levels. Meshes (ICT heads, Fran) are
 * dense and clean where the coarse net errs most, around the lips and lids; grids keep
 * the plain mask unless asked (their scanner data are the paper's, and the plain mask
 * reads in every version-1 reader). */
#define FIT_REFINE_MESH_LEVELS 2

static fsp_refine_report g_rep;
static int g_have;

int fit_refine_option(fit_refine_opts *o, int argc, char **argv, int *i)
{
    const char *a = argv[*i], *v;
    if (strcmp(a, "--refine") && strcmp(a, "--levels"))
        return 0;
    if (*i + 1 >= argc) {
        tool_error("%s needs a value", a);
        return -1;
    }
    v = argv[++*i];
    if (!strcmp(a, "--levels")) {
        long n;
        if (tool_parse_int(v, 1, FSP_REFINE_MAX_LEVEL, &n) != 0) {
            tool_error("--levels: '%s' is not an integer in 1..%d", v, FSP_REFINE_MAX_LEVEL);
            return -1;
        }
        o->levels = (int)n;
        o->levels_given = 1;
        return 1;
    }
    o->given = 1;
    o->regions = 0;
    if (!strcmp(v, "none"))
        return 1;
    if (!*v) {
        tool_error("--refine: an empty value is not none, mouth, eyes or mouth,eyes");
        return -1;
    }
    {
        const char *p = v;
        while (*p) {
            size_t n = strcspn(p, ",");
            int bit = n == 5 && !strncmp(p, "mouth", 5) ? FSP_REFINE_MOUTH
                      : n == 4 && !strncmp(p, "eyes", 4) ? FSP_REFINE_EYES : 0;
            if (!bit || (o->regions & bit)) {
                tool_error("--refine: '%s' is not none, mouth, eyes or mouth,eyes%s", v,
                           bit ? " (a region given twice)" : "");
                return -1;
            }
            o->regions |= bit;
            p += n;
            if (*p == ',' && *++p == '\0') {
                tool_error("--refine: '%s' ends in a comma", v);
                return -1;
            }
        }
    }
    return 1;
}

int fit_refine_defaults(fit_refine_opts *o, int mesh)
{
    if (!o->given)
        o->regions = mesh ? FSP_REFINE_MOUTH | FSP_REFINE_EYES : 0;
    if (!o->levels_given)
        o->levels = mesh ? FIT_REFINE_MESH_LEVELS : 1;
    if (o->levels_given && !o->regions) {
        tool_error("fit: --levels refines overlays; with --refine none there are none");
        return -1;
    }
    return 0;
}

int fit_refine_run(const fit_refine_opts *o, fsp_mask *mask, const fsp_scan *scan,
                   const fsp_params *params, const char *name)
{
    fsp_refine_desc d;
    fsp_diag diag = { 0, 0, -1, "", "" };
    fsp_result r;
    size_t wsize;
    void *work;
    int k;
    if (!o->regions)
        return 0;
    memset(&d, 0, sizeof d);
    d.regions = o->regions;
    d.levels = o->levels;
    wsize = fsp_refine_workspace_size(scan, &d);
    if (!(work = malloc(wsize))) {
        tool_error("out of memory");
        return -1;
    }
    r = fsp_refine_fit(mask, scan, params, &d, work, wsize, &g_rep, &diag);
    free(work);
    if (r != FSP_OK) {
        tool_report(name, r, &diag);
        return -1;
    }
    for (k = 0; k < g_rep.noverlays; k++)
        if (!isfinite(g_rep.overlay[k].rms_after)) {
            tool_error("%s: the overlay fit's errors are not finite; nothing written", name);
            return -1;
        }
    g_have = 1;
    return 0;
}

void fit_refine_print(int json, const fsp_fit_errors *base)
{
    int k, cps = 0;
    if (!g_have)
        return;
    for (k = 0; k < g_rep.noverlays; k++)
        cps += g_rep.overlay[k].cps;
    if (json) {
        printf(", \"refine\": {\"control_points\": %d, \"overlays\": [", cps);
        for (k = 0; k < g_rep.noverlays; k++) {
            const fsp_refine_overlay_report *r = &g_rep.overlay[k];
            printf("%s{\"name\": \"%s\", \"level\": %d, \"control_points\": %d, \"samples\": %d, "
                   "\"rms_before\": %.9g, \"rms_after\": %.9g, \"closest_without\": %.9g, "
                   "\"closest_with\": %.9g, \"left_out\": %s}",
                   k ? ", " : "", r->name, r->level, r->cps, r->samples, r->rms_before, r->rms_after,
                   r->closest_without, r->closest_with, r->worse ? "true" : "false");
        }
        printf("]");
        if (base)
            printf(", \"base\": {\"rms\": %.9g, \"max\": %.9g, \"rms_closest\": %.9g, "
                   "\"max_closest\": %.9g}",
                   base->rms, base->max, base->rms_closest, base->max_closest);
        printf("}");
        return;
    }
    printf("refine       %d overlay control points (region rms at the samples' parameters)\n", cps);
    for (k = 0; k < g_rep.noverlays; k++) {
        const fsp_refine_overlay_report *r = &g_rep.overlay[k];
        printf("  %-6s %d   %4d cps  %6d samples  rms %.6g -> %.6g  closest %.6g -> %.6g%s\n", r->name,
               r->level, r->cps, r->samples, r->rms_before, r->rms_after, r->closest_without,
               r->closest_with, r->worse ? "  left out: farther than without it" : "");
    }
    if (base)
        printf("  base     rms %.6g  max %.6g  rms_closest %.6g  max_closest %.6g   (the base fit "
               "alone; rms to max_closest above are the refined mask's)\n",
               base->rms, base->max, base->rms_closest, base->max_closest);
}
