/* tools/features/import.h — a mesh file to a range grid, as `facerender import` and
 * `facerender fit MESH` do it: read the mesh (.obj, .ply, .vtk, each optionally .gz),
 * find the head frame, scan a full turn, cut the face region, scan it at R x C, colour
 * it from the mesh or a texture image. */
#ifndef FSP_TOOL_IMPORT_H
#define FSP_TOOL_IMPORT_H

#include "facespline.h"
#include "detect.h"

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
    const char *texture;     /* colour from this PNG or JPEG through the mesh's texture
                              * coordinates; NULL: the image of the OBJ's own material */
    int no_material;         /* do not follow an OBJ's mtllib / usemtl / map_Kd */
    int quiet;               /* no note of the image used */
    /* A stage bar the caller has begun (NULL: none): the import steps it from
     * progress_at through progress_at + TOOL_IMPORT_STAGES. */
    struct tool_progress *progress;
    int progress_at;
} tool_import_opts;

/* The stages an import steps a progress bar through: reading, the head frame, the full
 * turn, the face region, the grid, the colour. */
#define TOOL_IMPORT_STAGES 6

/* Where the colour of an import came from. */
typedef enum tool_texture_source {
    TOOL_TEXTURE_NONE,     /* no image (the mesh's own vertex colours, if any) */
    TOOL_TEXTURE_OPTION,   /* --texture */
    TOOL_TEXTURE_MATERIAL  /* the OBJ's material: mtllib, usemtl, map_Kd */
} tool_texture_source;

/* What the import found, for reports. */
typedef struct tool_import_info {
    int nvertices, ntriangles;
    int legacy;
    fsp_head_frame frame;
    fsp_scan_window full, window;
    int have_landmarks;            /* the auto region's points (dlib: on the full turn; geometric:
                                    * on the coarse grid) */
    fsp_landmarks coarse_lm;
    tool_detection coarse_det;     /* and the whole detection there (the next detection's guide) */
    tool_texture_source texture_source;
    char texture[4096];            /* the image read (as opened), when there is one */
    char material[256];            /* TOOL_TEXTURE_MATERIAL: the material's name */
    char mtl[4096];                /* TOOL_TEXTURE_MATERIAL: its MTL file (as opened) */
    int texture_width, texture_height; /* as kept (TOOL_IMAGE_MAX_SIDE), and in the file */
    int texture_file_width, texture_file_height;
    fsp_scan_window coarse_window; /* have_landmarks: the coarse grid's window */
    int coarse_rows, coarse_cols;  /* and its size */
    int cavity;                    /* samples seen through an open mouth left out of the grid
                                    * (tool_import) */
    int mouth_open;                /* 1 when the mouth was found open (tool_mouth_open on the
                                    * coarse grid's points: the cut was made) */
} tool_import_info;

/* How far behind the lips, in eye distances, a sample seen inside the lips' outline is a
 * cavity sample (tool_import, fsp_scan_cut_cavity): the teeth, the tongue or the inside
 * of the head an open mouth shows, not skin of the face. A lip is about 0.1 eye distances
 * thick from front to back (6 mm of an adult's 63): a sample farther than that behind the
 * lip line is not the lips' front. */
#define TOOL_CAVITY_BEHIND 0.1
/* A mouth is open, and its cavity samples are left out, when its inner lips (the 68
 * points 61-63 and 67-65) lie at least this far apart across the view, in eye distances,
 * on average: a lip's thickness again. Lips closed, or parted by less, show a slit at
 * most, whose few samples lie under the mouth trim (the ICT-FaceKit random identities'
 * neutral lips, 0.007-0.015 apart, show the teeth in up to 28 samples of 40 000; jawOpen
 * parts them by 0.44-0.48, at 0.6 with a smile by 0.30); they are kept, so a closed mouth
 * is fitted as it always was. */
#define TOOL_MOUTH_OPEN 0.1

/* 1 when detection d's 68 points (dlib's: 0 for any other) have the mouth open: the inner
 * lips 61-63 and 67-65 at least TOOL_MOUTH_OPEN eye distances apart across d's view, on
 * average. *eye (the distance between the eye centres, means of 36-41 and 42-47) and
 * *gap (the inner lips' mean distance across the view) are set when d has the points and
 * a view direction; either may be NULL. */
int tool_mouth_open(const tool_detection *d, double *eye, double *gap);

/* What the tools read of a mesh, so that memory stays bounded whatever a small file
 * inflates to: at most 256 MiB of text (a file, or a .gz once inflated), 2 097 152
 * vertices and 4 194 304 triangles. Held at once: the text, 68 bytes a vertex (position,
 * texture coordinate, colour, the OBJ's vt) and 12 a triangle: at most about 440 MiB. */
#define TOOL_MAX_MESH_TEXT ((size_t)256 << 20)
#define TOOL_MAX_MESH_VERTICES (1 << 21)
#define TOOL_MAX_MESH_TRIANGLES (1 << 22)

/* 1 when argv[*i] is an import option (its values consumed, *i advanced to the last one),
 * 0 when it is not, -1 after printing a usage error. */
int tool_import_option(tool_import_opts *o, int argc, char **argv, int *i);

/* Reads a mesh into heap buffers, within the limits above; 0 on success, else a message
 * naming the file (and the line, for a syntax error). tool_free_mesh releases them. */
int tool_load_mesh(fsp_mesh *mesh, const char *path);
void tool_free_mesh(fsp_mesh *mesh);

/* 1 when path names a mesh file (.obj .ply .vtk, or those with .gz). */
int tool_is_mesh_path(const char *path);

/* The grid of `path` as the options say (a heap scan: free()), NULL with a message on
 * failure. `info` may be NULL. With --region auto and the dlib detector, the samples seen
 * through an open mouth are left out (missing, as samples the scanner did not see): those
 * inside the outline of the lips (the 68 points 48-59 found on the coarse grid) and more
 * than TOOL_CAVITY_BEHIND eye distances behind it, along the view the points were found
 * in, when the mouth is open (TOOL_MOUTH_OPEN); info->cavity counts them (0 for a
 * closed mouth). Colour comes from --texture when given; else, for an OBJ,
 * from the image of its material: the `mtllib` files (relative to the OBJ's folder), the
 * material of `usemtl` that most faces use (or, with no `usemtl`, the first material
 * with a `map_Kd`), its `map_Kd` image (relative to the OBJ's folder, then to the MTL's).
 * A library or image that is not there is a warning (the mesh is imported without that
 * colour); one that is there but cannot be read is an error. The image used is noted on
 * stderr unless quiet, and told in info. */
fsp_scan *tool_import(const char *path, const tool_import_opts *o, tool_import_info *info);

/* The characteristic points of a grid, found automatically; 0 on success, -1 with a
 * message (naming `what`) otherwise. */
int tool_detect_landmarks(fsp_landmarks *lm, const fsp_scan *scan, const char *what,
                          const char *hint);
/* The hint for points not found on a grid made with these options (mesh: 1 when the grid
 * is a mesh imported with them, 0 for a grid file): what the user has not tried yet. */
const char *tool_import_hint(const tool_import_opts *o, int mesh);

#endif
