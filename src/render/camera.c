/* src/render/camera.c — framing a mask, the named views, the hole texture and the matrices.
 * Plain C: no GL here, so all of it is testable without a context. */
#include <math.h>
#include <string.h>

#include "facespline/render.h"
#include "render_int.h"
#include "../vec_int.h"

static void sub3(fsp_real o[3], const fsp_real a[3], const fsp_real b[3])
{
    o[0] = a[0] - b[0];
    o[1] = a[1] - b[1];
    o[2] = a[2] - b[2];
}

fsp_result fsp_camera_frame_mask(fsp_camera *cam, const fsp_mask *mask)
{
    /* The eye centres give the x axis: the surface points at the Greville values of
     * control points (row, col) (5, 6) and (5, 9). (The control points themselves can sit
     * centimetres deep in a real scan's eye sockets, unequally, which turned the view.) */
    fsp_real re[FSP_MASK_DIM], le[FSP_MASK_DIM];
    fsp_real x[3], y[3], z[3], top[3], bottom[3], lo[3], hi[3], d[3], t;
    int r, c, k;
    fsp_camera out;
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++)
            for (k = 0; k < 3; k++)
                if (!isfinite(mask->cp[r][c][k]))
                    return FSP_E_NOT_FINITE;
    fsp_mask_eval(mask, 4.0, 5.0, re, NULL, NULL);
    fsp_mask_eval(mask, 4.0, 8.0, le, NULL, NULL);
    sub3(x, le, re);
    if (fspi_normalize3(x) <= 0)
        return FSP_E_DEGENERATE;
    /* Up is the mask's own vertical, the centroid of the top row minus that of the bottom
     * row, square to the eye line: upright heads stay upright in every view. (The face
     * frame's y, eyes minus mouth, leans back by the lips standing out: 16 degrees on the
     * synthetic face.) */
    for (k = 0; k < 3; k++) {
        top[k] = 0.0;
        bottom[k] = 0.0;
        for (c = 0; c < FSP_MASK_COLS; c++) {
            top[k] += mask->cp[0][c][k] / FSP_MASK_COLS;
            bottom[k] += mask->cp[FSP_MASK_ROWS - 1][c][k] / FSP_MASK_COLS;
        }
    }
    sub3(y, top, bottom);
    t = fspi_dot3(y, x);
    for (k = 0; k < 3; k++)
        y[k] -= t * x[k];
    if (fspi_normalize3(y) <= 1e-12 * (1.0 + sqrt(fspi_dot3(top, top))))
        return FSP_E_DEGENERATE;
    fspi_cross3(z, x, y);
    /* The bounding box of the surface in this frame, from a 41 x 53 grid of its points.
     * (The control points' box can be much larger than the surface: border control
     * points that few samples constrain stand off it, and framing on them pushed real
     * scans off centre.) A 4 % margin keeps posed faces in view. */
    for (k = 0; k < 3; k++) {
        lo[k] = HUGE_VAL;
        hi[k] = -HUGE_VAL;
    }
    for (r = 0; r <= 40; r++)
        for (c = 0; c <= 52; c++) {
            fsp_real p[FSP_MASK_DIM], l[3];
            fsp_mask_eval(mask, FSP_MASK_UMAX * r / 40.0, FSP_MASK_WMAX * c / 52.0, p, NULL, NULL);
            l[0] = fspi_dot3(p, x);
            l[1] = fspi_dot3(p, y);
            l[2] = fspi_dot3(p, z);
            for (k = 0; k < 3; k++) {
                lo[k] = l[k] < lo[k] ? l[k] : lo[k];
                hi[k] = l[k] > hi[k] ? l[k] : hi[k];
            }
        }
    for (k = 0; k < 3; k++) {
        fsp_real pad = 0.04 * (hi[k] - lo[k]);
        lo[k] -= pad;
        hi[k] += pad;
    }
    memset(&out, 0, sizeof out);
    for (k = 0; k < 3; k++) {
        d[k] = 0.5 * (hi[k] - lo[k]);
        out.x[k] = x[k];
        out.y[k] = y[k];
        out.z[k] = z[k];
    }
    /* The box's centre back in world coordinates: sum over the axes of centre times axis. */
    for (k = 0; k < 3; k++)
        out.target[k] = 0.5 * (lo[0] + hi[0]) * x[k] + 0.5 * (lo[1] + hi[1]) * y[k] +
                        0.5 * (lo[2] + hi[2]) * z[k];
    out.radius = sqrt(fspi_dot3(d, d));
    if (!(out.radius > 0))
        return FSP_E_DEGENERATE;
    *cam = out;
    return FSP_OK;
}

fsp_result fsp_camera_view(fsp_real *yaw, fsp_real *pitch, const char *name)
{
    static const struct {
        const char *name;
        fsp_real yaw, pitch;
    } views[] = { { "front", 0, 0 }, { "three-quarter", 35, 10 }, { "profile", 90, 0 } };
    size_t i;
    for (i = 0; i < sizeof views / sizeof views[0]; i++)
        if (!strcmp(name, views[i].name)) {
            *yaw = views[i].yaw;
            *pitch = views[i].pitch;
            return FSP_OK;
        }
    return FSP_E_UNKNOWN_NAME;
}

/* Sorts a few reals (insertion sort: a trim has at most FSP_TRIM_MAX_POINTS crossings). */
static void sort_reals(fsp_real *a, int n)
{
    int i, j;
    for (i = 1; i < n; i++) {
        fsp_real v = a[i];
        for (j = i; j > 0 && a[j - 1] > v; j--)
            a[j] = a[j - 1];
        a[j] = v;
    }
}

void fsp_render_trim_raster(unsigned char *out, int size, const fsp_mask *mask)
{
    int i, k;
    memset(out, 255, (size_t)size * (size_t)size);
    for (i = 0; i < size; i++) {
        fsp_real u = FSP_MASK_UMAX * (i + 0.5) / size;
        for (k = 0; k < mask->ntrims; k++) {
            const fsp_trim *t = &mask->trims[k];
            fsp_real xs[FSP_TRIM_MAX_POINTS];
            int n = 0, a, b, p;
            /* Crossings of the scanline with each edge, half-open in u so a vertex on the
             * line counts once: the even-odd rule of fsp_mask_trim_at. */
            for (a = 0, b = t->n - 1; a < t->n; b = a++) {
                fsp_real ua = t->uw[a][0], ub = t->uw[b][0];
                if ((ua > u) != (ub > u))
                    xs[n++] = t->uw[b][1] + (t->uw[a][1] - t->uw[b][1]) * (u - ub) / (ua - ub);
            }
            sort_reals(xs, n);
            for (p = 0; p + 1 < n; p += 2) {
                /* Texel j is inside when its centre w lies in [xs[p], xs[p+1]). */
                fsp_real j0 = ceil(xs[p] * size / FSP_MASK_WMAX - 0.5);
                fsp_real j1 = ceil(xs[p + 1] * size / FSP_MASK_WMAX - 0.5);
                int ja = j0 < 0 ? 0 : j0 > size ? size : (int)j0;
                int jb = j1 < 0 ? 0 : j1 > size ? size : (int)j1;
                if (jb > ja)
                    memset(out + (size_t)i * (size_t)size + (size_t)ja, 0, (size_t)(jb - ja));
            }
        }
    }
}

void fspi_render_camera_matrices(const fsp_camera *cam, int width, int height, float view[16],
                            float proj[16], fsp_real *znear, fsp_real *zfar)
{
    fsp_real yaw = cam->yaw * 3.14159265358979323846 / 180.0;
    fsp_real pitch = cam->pitch * 3.14159265358979323846 / 180.0;
    fsp_real fov = (cam->fov > 0 ? cam->fov : 20.0) * 3.14159265358979323846 / 180.0;
    fsp_real back[3], eye[3], right[3], up[3], dist, n, f, sx, sy, th;
    int k;
    for (k = 0; k < 3; k++)
        back[k] = cos(pitch) * sin(yaw) * cam->x[k] + sin(pitch) * cam->y[k] +
                  cos(pitch) * cos(yaw) * cam->z[k];
    fspi_normalize3(back);
    dist = cam->ortho ? 4.0 * cam->radius : cam->radius / sin(0.5 * fov) * 1.02;
    for (k = 0; k < 3; k++)
        eye[k] = cam->target[k] + dist * back[k];
    fspi_cross3(right, cam->y, back);
    if (fspi_normalize3(right) <= 0) { /* looking straight down the face's y axis */
        for (k = 0; k < 3; k++)
            right[k] = cam->x[k];
    }
    fspi_cross3(up, back, right);
    fspi_normalize3(up);
    /* The view matrix (column-major): rows right, up, back; translation -R eye. */
    memset(view, 0, 16 * sizeof *view);
    for (k = 0; k < 3; k++) {
        view[4 * k + 0] = (float)right[k];
        view[4 * k + 1] = (float)up[k];
        view[4 * k + 2] = (float)back[k];
    }
    view[12] = (float)-fspi_dot3(right, eye);
    view[13] = (float)-fspi_dot3(up, eye);
    view[14] = (float)-fspi_dot3(back, eye);
    view[15] = 1.0f;
    /* Near and far keep a scan that reaches past the mask (ears, neck) inside. */
    n = dist - 3.0 * cam->radius;
    if (n < 0.05 * dist)
        n = 0.05 * dist;
    f = dist + 3.0 * cam->radius;
    th = cam->ortho ? cam->radius : tan(0.5 * fov);
    if (width >= height) {
        sy = 1.0 / th;
        sx = sy * height / width;
    } else {
        sx = 1.0 / th;
        sy = sx * width / height;
    }
    memset(proj, 0, 16 * sizeof *proj);
    proj[0] = (float)sx;
    /* Negative: GL's first row is the bottom one; flipping y makes glReadPixels return the
     * top row first, as images are stored. The winding flips with it (see render.c). */
    proj[5] = (float)-sy;
    if (cam->ortho) {
        proj[10] = (float)(-2.0 / (f - n));
        proj[14] = (float)(-(f + n) / (f - n));
        proj[15] = 1.0f;
    } else {
        proj[10] = (float)(-(f + n) / (f - n));
        proj[11] = -1.0f;
        proj[14] = (float)(-2.0 * f * n / (f - n));
    }
    *znear = n;
    *zfar = f;
}

void fspi_render_project(const float view[16], const float proj[16], const fsp_real p[3],
                    fsp_real ndc[3])
{
    fsp_real e[4], c[4];
    int i;
    for (i = 0; i < 4; i++)
        e[i] = view[i] * p[0] + view[4 + i] * p[1] + view[8 + i] * p[2] + view[12 + i];
    for (i = 0; i < 4; i++)
        c[i] = proj[i] * e[0] + proj[4 + i] * e[1] + proj[8 + i] * e[2] + proj[12 + i] * e[3];
    if (c[3] <= 1e-12)
        c[3] = 1e-12;
    ndc[0] = c[0] / c[3];
    ndc[1] = c[1] / c[3];
    ndc[2] = c[2] / c[3];
}
