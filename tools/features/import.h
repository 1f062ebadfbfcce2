/* tools/features/import.h — a mesh file to a range grid, as `facerender import` and
 * `facerender fit MESH` do it: read the mesh (.obj, .ply, .vtk, each optionally .gz),
 * find the head frame, scan a full turn, cut the face region, scan it at R x C, colour
 * it from the mesh or a texture image. */
#ifndef FSP_TOOL_IMPORT_H
#define FSP_TOOL_IMPORT_H

#include "facespline.h"

/* The full cylindrical grid the region's cells refer to (the Cyberware's 512 x 512). */
#define TOOL_FULL_ROWS 512
#define TOOL_FULL_COLS 512

typedef enum tool_region { TOOL_REGION_AUTO, TOOL_REGION_WHOLE, TOOL_REGION_CELLS } tool_region;

typedef struct tool_import_opts {
    int rows, cols;          /* 0: 200 each */
    tool_region region;
    int r0, r1, c0, c1;      /* TOOL_REGION_CELLS: cells of the full grid, ends included */
    int legacy;              /* --axis given: scan about the mesh's y axis (as before) */
    fsp_cylinder_desc cyl;   /* legacy: the axis */
    const char *texture;     /* colour from this PNG through the mesh's texture coordinates */
} tool_import_opts;

/* What the import found, for reports. */
typedef struct tool_import_info {
    int nvertices, ntriangles;
    int legacy;
    fsp_head_frame frame;
    fsp_scan_window full, window;
    int have_landmarks;            /* the auto region's points (dlib: on the full turn; geometric:
                                    * on the coarse grid) */
    fsp_landmarks coarse_lm;
} tool_import_info;

/* 1 when argv[*i] is an import option (its values consumed, *i advanced to the last one),
 * 0 when it is not, -1 after printing a usage error. */
int tool_import_option(tool_import_opts *o, int argc, char **argv, int *i);

/* Reads a mesh into heap buffers; 0 on success. tool_free_mesh releases them. */
int tool_load_mesh(fsp_mesh *mesh, const char *path);
void tool_free_mesh(fsp_mesh *mesh);

/* 1 when path names a mesh file (.obj .ply .vtk, or those with .gz). */
int tool_is_mesh_path(const char *path);

/* The grid of `path` as the options say (a heap scan: free()), NULL with a message on
 * failure. `info` may be NULL. */
fsp_scan *tool_import(const char *path, const tool_import_opts *o, tool_import_info *info);

/* The characteristic points of a grid, found automatically; 0 on success, -1 with a
 * message (naming `what`) otherwise. */
int tool_detect_landmarks(fsp_landmarks *lm, const fsp_scan *scan, const char *what,
                          const char *hint);
/* The hint for points not found on a grid made with these options (mesh: 1 when the grid
 * is a mesh imported with them, 0 for a grid file): what the user has not tried yet. */
const char *tool_import_hint(const tool_import_opts *o, int mesh);

#endif
