/* tools/features/heatmap.h — the fit error as a colour map on the scan (facerender eval
 * --heatmap): each sample's distance to the mask, shaded on the scan's surface seen from
 * the front, with a scale bar. */
#ifndef FSP_TOOL_HEATMAP_H
#define FSP_TOOL_HEATMAP_H

#include "facespline.h"
#include "tool.h"

/* The picture: the face in a square on the left, the scale bar in a panel on the right. */
#define TOOL_HEATMAP_FACE 512
#define TOOL_HEATMAP_PANEL 160
#define TOOL_HEATMAP_WIDTH (TOOL_HEATMAP_FACE + TOOL_HEATMAP_PANEL)
#define TOOL_HEATMAP_HEIGHT TOOL_HEATMAP_FACE

/* The colour map at t (clamped to [0, 1]): matplotlib's viridis (perceptually uniform,
 * dark violet at 0, yellow at 1) at t = 0, 1/8, ..., 1, linear between; rgb in 0..1. */
void tool_heatmap_colour(double t, double rgb[3]);

/* The distance of each valid sample to the surface of `mask` (with overlays the refined
 * surface): the closest point found by fsp_fit_project from the sample's parameters,
 * capped by the distance at the parameters
 * themselves (what fsp_fit_errors_compute's rms_closest and max_closest are made of).
 * dist[i] is -1 for a missing sample. `prog` (may be NULL) steps once per grid row. */
void tool_heatmap_distances(double *dist, const fsp_mask *mask, const fsp_scan *scan,
                            const fsp_params *params, tool_progress *prog);

/* The default top of the scale: the 99th percentile of the valid distances, so that a
 * few outlying samples do not wash the rest into the bottom colour; never less than
 * 1e-6 of the scan's bounding-box diagonal, below which a distance is round-off. */
double tool_heatmap_default_max(const double *dist, const fsp_scan *scan);

/* The bounding-box diagonal of the scan's valid samples. */
double tool_heatmap_scan_size(const fsp_scan *scan);

/* Draws the picture into rgba (TOOL_HEATMAP_WIDTH x TOOL_HEATMAP_HEIGHT RGBA8, top row
 * first): the scan's grid as triangles (a cell with four valid corners gives two, with
 * three one), seen along -z of the mask's frame (fsp_camera_frame_mask) without
 * perspective, coloured by distance / max (clamped at the top colour), matte-lit from the
 * upper left (no highlight, so a colour always reads as a distance), on white; the scale
 * bar has ticks at round values labelled in the scan's units. 0, or -1 with a message
 * naming `mask_path` when the mask gives no frame or the scan no triangle. */
int tool_heatmap_draw(unsigned char *rgba, const fsp_mask *mask, const fsp_scan *scan,
                      const double *dist, double max, const char *mask_path);

/* The whole of `facerender eval --heatmap`: distances, the mask-on-scan check, the
 * picture, written as PNG through tool_out_open / tool_out_commit. max <= 0 means the
 * default. Prints the scale used on stderr unless quiet. 0, or -1 with a message. */
int tool_heatmap_write(const char *out, const fsp_mask *mask, const char *mask_path,
                       const fsp_scan *scan, const char *scan_path, const fsp_params *params,
                       double max, int quiet);

#endif
