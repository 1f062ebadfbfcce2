/* include/facespline/render.h — librender (libfacespline-render.a): offline rendering of a
 * mask with OSMesa, and the PNG and OpenEXR encoders.
 *
 * Not part of the core: this library links libpng and OpenEXRCore (and -ldl -lpthread),
 * loads OSMesa at the first fsp_renderer_create (libOSMesa.so.8, or the library the
 * environment variable FSP_OSMESA_LIBRARY names; a program that never draws never loads
 * it), allocates (the GL context and its buffers) and is not thread-safe (one fsp_renderer
 * per thread).
 * It never prints and never touches the file system: encoders write to an fsp_sink_fn,
 * so the caller decides where the bytes go (the tools write a temporary file and rename).
 * No GL type appears here. Each function below lists every result code it returns; a
 * failed allocation is FSP_E_NOMEM everywhere.
 *
 * The picture: a perspective camera orbits the mask's frame (x from the subject's right eye
 * to the left eye, y up along the mask from its chin row to its forehead row, square to x,
 * z = x × y out of the face), aimed at the centre of the control points' bounding box and
 * far enough back that their bounding sphere fills the frame.
 * Skin is Blinn–Phong with a key light (upper left, in front) and a weaker fill light
 * (right), both fixed to the camera, so every view is lit alike. Holes: the trims of the
 * mask are rasterised into a parameter-space mask texture over (w / 13, u / 10); a fragment
 * whose interpolated (u, w) falls inside a hole is discarded. Because the test is in
 * parameter space, the holes follow the surface as the control points move.
 *
 * Images are top row first, RGBA, straight alpha, in display (sRGB-like) values; no gamma
 * correction is applied anywhere. */
#ifndef FACESPLINE_RENDER_H
#define FACESPLINE_RENDER_H

#include <stddef.h>
#include <stdint.h>

#include "facespline/config.h"
#include "facespline/diag.h"
#include "facespline/mask.h"
#include "facespline/scan.h"
#include "facespline/tess.h"

#define FSP_RENDER_MAX_SIZE 16384
#define FSP_RENDER_DEFAULT_SIZE 512
#define FSP_RENDER_DEFAULT_SAMPLES 4
/* The side of the parameter-space hole texture (texels along w and along u). */
#define FSP_RENDER_TRIM_SIZE 1024

/* What the colour buffers hold; it fixes what fsp_renderer_read returns. */
typedef enum fsp_pixel_kind {
    FSP_PIXEL_U8,   /* 8 bits per channel (PNG 8) */
    FSP_PIXEL_U16,  /* 16 bits per channel (PNG 16) */
    FSP_PIXEL_F32   /* float per channel, plus the Z buffer (OpenEXR) */
} fsp_pixel_kind;

typedef struct fsp_renderer_desc {
    int width, height;   /* 0: FSP_RENDER_DEFAULT_SIZE; 1..FSP_RENDER_MAX_SIZE */
    int samples;         /* 0: 4; 1: no multisampling; at most what the driver offers */
    fsp_pixel_kind pixels;
    int force_compat;    /* skip the core profile and take the compatibility one */
} fsp_renderer_desc;

typedef struct fsp_renderer fsp_renderer;

/* Creates the OSMesa context (OpenGL 3.3 core when available, otherwise a compatibility
 * context of at least 3.0), the multisampled framebuffer and the shaders. Returns FSP_OK,
 * FSP_E_RANGE for a bad size or sample count (diag says which), FSP_E_UNSUPPORTED when the
 * OSMesa library cannot be loaded (diag field "OSMesa", its message naming the library) or
 * no context or framebuffer can be made (diag holds the GL reason), or FSP_E_NOMEM. */
fsp_result fsp_renderer_create(fsp_renderer **out, const fsp_renderer_desc *desc, fsp_diag *diag);
void fsp_renderer_destroy(fsp_renderer *r);
/* A renderer draws in one thread at a time: creating, drawing and reading make its context
 * current in the calling thread, and it stays so. Release ends that in the calling thread,
 * so that another thread may take the renderer next (e.g. one that set it up while the
 * other did other work). A later call from this thread makes it current again. */
void fsp_renderer_release(fsp_renderer *r);

/* "OpenGL 4.5 (Core Profile) Mesa 22.3.6, llvmpipe ..., 4x MSAA" — for logs. */
const char *fsp_renderer_info(const fsp_renderer *r);
/* 1 when the context is a core profile, 0 for the compatibility fallback. */
int fsp_renderer_is_core(const fsp_renderer *r);
/* The samples actually used. */
int fsp_renderer_samples(const fsp_renderer *r);

/* An RGBA8 texture for the mask's (s, t) coordinates: (0, 0) is the top-left texel, the
 * way fsp_fit maps a scan grid to texture space. Copied into GL; NULL clears it. */
void fsp_renderer_set_texture(fsp_renderer *r, const unsigned char *rgba, int width, int height);

/* Where the camera is. Zero yaw and pitch look at the face from the front (along -z of
 * the mask's frame). Positive yaw moves the camera towards the subject's left (+x), so the
 * viewer sees more of that cheek; positive pitch moves it up. */
typedef struct fsp_camera {
    fsp_real target[3];           /* the point at the image centre */
    fsp_real x[3], y[3], z[3];    /* the mask's frame (orthonormal) */
    fsp_real radius;              /* what must fit in the frame around target */
    fsp_real yaw, pitch;          /* degrees */
    fsp_real fov;                 /* degrees across the shorter image side; 0: 20 */
    int ortho;                    /* nonzero: orthographic, `radius` the half-extent of
                                   * the shorter image side; the eye stands at
                                   * target + 4 radius * back, back the unit vector from
                                   * target towards the camera (z for zero yaw and pitch),
                                   * and sees from 1 to 7 radii away */
} fsp_camera;

/* Frames `mask`: x from the right to the left eye centre (control points (5, 6) and
 * (5, 9)), y from the centroid of the bottom row of control points to that of the top row,
 * made square to x (the face frame's y, eyes minus mouth, leans back with the lips), and
 * the bounding box of all control points in those axes. yaw, pitch and fov are left at
 * zero. Returns FSP_OK, FSP_E_DEGENERATE when the eyes coincide or the rows' axis is
 * parallel to the eye line, or FSP_E_NOT_FINITE for a non-finite control point. */
fsp_result fsp_camera_frame_mask(fsp_camera *cam, const fsp_mask *mask);

/* The views of `facerender render --view`: "front" (0, 0), "three-quarter" (35, 10),
 * "profile" (90, 0): FSP_OK. FSP_E_UNKNOWN_NAME for any other name. */
fsp_result fsp_camera_view(fsp_real *yaw, fsp_real *pitch, const char *name);

/* One picture. A zero field means its default. */
typedef struct fsp_scene {
    const fsp_mask *mask;     /* the (posed) mask to draw; may be NULL when scan is set */
    int nu, nw;               /* tessellation; 0: FSP_TESS_DEFAULT_NU x _NW (61 x 79) */
    int no_holes;             /* draw through the trims */
    int textured;             /* use the texture set with fsp_renderer_set_texture */
    int net;                  /* overlay the control net of `mask` (the paper's Fig. 1) */
    const fsp_scan *scan;     /* also draw this range grid as a shaded surface (a cell with
                               * four valid corners as two triangles, with three as one) */
    int scan_only;            /* draw the scan and not the mask surface (Fig. 6, left) */
    int scan_color;           /* the scan's albedo is its own colour where it has one */
    int no_depth;             /* FSP_PIXEL_F32: the colours alone; the depths are not drawn
                               * (fsp_renderer_read then needs img->z NULL) */
    int lambert;              /* one light, diffuse only (no fill, no highlight):
                               * albedo * (0.15 + 0.85 max(n . l, 0)), the light from
                               * `light` (in the camera's right, up, back axes; all 0:
                               * 40 degrees above the view direction) */
    fsp_real light[3];
    float skin[3];            /* untextured albedo; all 0: a skin tone */
    float background[4];      /* RGBA 0..1 */
    fsp_camera camera;
} fsp_scene;

/* Seconds spent in each stage of the last fsp_renderer_draw / fsp_renderer_read. */
typedef struct fsp_render_times {
    double tessellate;   /* fsp_tess_run and the hole texture when the trims changed */
    double draw;         /* upload, draw and MSAA resolve, up to glFinish */
    double read;         /* glReadPixels and the conversion to the image */
} fsp_render_times;

/* Draws `scene`. Returns FSP_OK, FSP_E_RANGE for a bad tessellation size,
 * FSP_E_NOT_FINITE for a non-finite vertex, FSP_E_DEGENERATE for a zero-radius camera,
 * FSP_E_UNSUPPORTED when GL reports an error (diag holds it), or FSP_E_NOMEM. `times`
 * may be NULL. */
fsp_result fsp_renderer_draw(fsp_renderer *r, const fsp_scene *scene, fsp_render_times *times,
                             fsp_diag *diag);

/* An image in caller memory: width * height * 4 channels of the renderer's pixel kind
 * (uint8_t, uint16_t or float), top row first; z (width * height floats) only for
 * FSP_PIXEL_F32 and may be NULL. */
typedef struct fsp_image {
    int width, height;
    fsp_pixel_kind kind;
    void *rgba;
    float *z;
} fsp_image;

/* Bytes of the rgba buffer of a width x height image of `kind`. */
size_t fsp_image_bytes(int width, int height, fsp_pixel_kind kind);

/* Reads back the last drawing into `img` (size and kind must match the renderer).
 * Z is the distance along the view axis from the camera to the surface, in the mask's
 * units (metres for a fitted face); background pixels get +infinity. With a fully
 * transparent black background (0 0 0 0) the anti-aliased edges are un-premultiplied for
 * U8 and U16, so a PNG carries straight alpha; F32 (for OpenEXR) stays premultiplied
 * over the background, which is OpenEXR's convention. Returns FSP_OK, FSP_E_RANGE when
 * the size or kind of `img` does not match the renderer, or FSP_E_NOMEM. */
fsp_result fsp_renderer_read(fsp_renderer *r, fsp_image *img, fsp_render_times *times);

/* The parameter-space hole texture of `mask` (what the renderer uses): size x size bytes,
 * row i at u = 10 (i + 0.5) / size, column j at w = 13 (j + 0.5) / size; 0 inside a trim
 * (even-odd rule per polygon, union over polygons), 255 outside. */
void fsp_render_trim_raster(unsigned char *out, int size, const fsp_mask *mask);

/* PNG encoding options. */
typedef struct fsp_png_desc {
    int compression;   /* zlib level 0..9; -1 (or any negative): the fast default, 1 */
} fsp_png_desc;

/* Encodes `img` (FSP_PIXEL_U8 or FSP_PIXEL_U16) as an RGBA PNG of 8 or 16 bits. The filter
 * follows the level: none for 0, sub for 1..3, libpng's adaptive choice for 4..9.
 * Deterministic: no time stamp, no text chunks. Returns FSP_OK, FSP_E_IO when the sink
 * fails, FSP_E_UNSUPPORTED for another pixel kind or when libpng fails (diag holds its
 * message), or FSP_E_NOMEM. */
fsp_result fsp_png_encode(const fsp_image *img, const fsp_png_desc *desc, fsp_sink_fn sink,
                          void *user, fsp_diag *diag);

/* Decodes a PNG (any colour type and depth) to RGBA8 in a malloc'ed buffer the caller
 * frees. Returns FSP_OK, FSP_E_SYNTAX when it is not a readable PNG, FSP_E_TOO_LARGE
 * above FSP_RENDER_MAX_SIZE on a side, or FSP_E_NOMEM. */
fsp_result fsp_png_decode(unsigned char **rgba, int *width, int *height, const void *buf,
                          size_t len, fsp_diag *diag);

/* Encodes `img` (FSP_PIXEL_F32) as a scanline OpenEXR file: R G B A as half, Z as float
 * (ZIP compression, 16 lines per chunk). The image is built in memory and passed to the
 * sink in one piece. When img->z is NULL, Z is +infinity everywhere. Returns FSP_OK,
 * FSP_E_IO when the sink fails, FSP_E_UNSUPPORTED for another pixel kind or when
 * OpenEXRCore fails (diag holds its message), or FSP_E_NOMEM. */
fsp_result fsp_exr_encode(const fsp_image *img, fsp_sink_fn sink, void *user, fsp_diag *diag);

#endif
