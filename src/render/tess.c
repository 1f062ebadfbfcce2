/* src/render/tess.c — the per-frame tessellation of the mask, separably.
 *
 * Same vertices, attributes and triangles as fsp_mask_tessellate (tests/test_render.c
 * compares the two), but the basis functions of the nu + nw parameter values are computed
 * once per grid size and the surface is contracted along u, then along w: about 0.2 ms for
 * the default 61 x 79 grid against 3 ms for point-by-point evaluation, which matters when an
 * animation re-tessellates every frame. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "facespline/render.h"
#include "render_int.h"

#define K FSP_MASK_ORDER

int fspi_render_tess_prepare(fspi_render_tess *t, int nu, int nw)
{
    int i;
    const fsp_real *ku = fsp_mask_knots_u(), *kw = fsp_mask_knots_w();
    if (t->nu == nu && t->nw == nw)
        return 0;
    free(t->bu);
    free(t->bw);
    free(t->su);
    free(t->sw);
    memset(t, 0, sizeof *t);
    t->bu = malloc((size_t)nu * 2 * K * sizeof *t->bu);
    t->bw = malloc((size_t)nw * 2 * K * sizeof *t->bw);
    t->su = malloc((size_t)nu * sizeof *t->su);
    t->sw = malloc((size_t)nw * sizeof *t->sw);
    if (!t->bu || !t->bw || !t->su || !t->sw) {
        fspi_render_tess_free(t);
        return -1;
    }
    for (i = 0; i < nu; i++) {
        fsp_real u = FSP_MASK_UMAX * (fsp_real)i / (fsp_real)(nu - 1);
        t->su[i] = fsp_bspline_span(ku, FSP_MASK_ROWS, K, u);
        fsp_bspline_basis(ku, K, t->su[i], u, 1, t->bu + (size_t)i * 2 * K);
    }
    for (i = 0; i < nw; i++) {
        fsp_real w = FSP_MASK_WMAX * (fsp_real)i / (fsp_real)(nw - 1);
        t->sw[i] = fsp_bspline_span(kw, FSP_MASK_COLS, K, w);
        fsp_bspline_basis(kw, K, t->sw[i], w, 1, t->bw + (size_t)i * 2 * K);
    }
    t->nu = nu;
    t->nw = nw;
    return 0;
}

void fspi_render_tess_free(fspi_render_tess *t)
{
    free(t->bu);
    free(t->bw);
    free(t->su);
    free(t->sw);
    memset(t, 0, sizeof *t);
}

void fspi_render_tess_run(const fspi_render_tess *t, const fsp_mask *mask, const fsp_tess *out)
{
    int i, j, c, k, d, nu = t->nu, nw = t->nw;
    fsp_surface s;
    fsp_mask_surface(mask, &s);
    for (i = 0; i < nu; i++) {
        /* Contract along u: row[c] = S(u_i, column c), drow[c] its u-derivative. */
        fsp_real row[FSP_MASK_COLS][FSP_MASK_DIM], drow[FSP_MASK_COLS][FSP_MASK_DIM];
        const fsp_real *b = t->bu + (size_t)i * 2 * K;
        fsp_real u = FSP_MASK_UMAX * (fsp_real)i / (fsp_real)(nu - 1);
        int r0 = t->su[i] - K + 1;
        for (c = 0; c < FSP_MASK_COLS; c++)
            for (d = 0; d < FSP_MASK_DIM; d++) {
                fsp_real a = 0, da = 0;
                for (k = 0; k < K; k++) {
                    a += b[k] * mask->cp[r0 + k][c][d];
                    da += b[K + k] * mask->cp[r0 + k][c][d];
                }
                row[c][d] = a;
                drow[c][d] = da;
            }
        for (j = 0; j < nw; j++) {
            const fsp_real *e = t->bw + (size_t)j * 2 * K;
            fsp_real p[FSP_MASK_DIM], pu[3], pw[3], n[3], len;
            fsp_real w = FSP_MASK_WMAX * (fsp_real)j / (fsp_real)(nw - 1);
            int c0 = t->sw[j] - K + 1;
            size_t v = (size_t)i * (size_t)nw + (size_t)j;
            for (d = 0; d < FSP_MASK_DIM; d++) {
                fsp_real a = 0;
                for (k = 0; k < K; k++)
                    a += e[k] * row[c0 + k][d];
                p[d] = a;
            }
            for (d = 0; d < 3; d++) {
                fsp_real a = 0, bb = 0;
                for (k = 0; k < K; k++) {
                    a += e[k] * drow[c0 + k][d];
                    bb += e[K + k] * row[c0 + k][d];
                }
                pu[d] = a;
                pw[d] = bb;
            }
            n[0] = pu[1] * pw[2] - pu[2] * pw[1];
            n[1] = pu[2] * pw[0] - pu[0] * pw[2];
            n[2] = pu[0] * pw[1] - pu[1] * pw[0];
            len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            if (len > 0) {
                n[0] /= len;
                n[1] /= len;
                n[2] /= len;
            } else if (!fsp_surface_normal(&s, u < 5 ? u + 1e-4 : u - 1e-4,
                                           w < 6.5 ? w + 1e-4 : w - 1e-4, n)) {
                /* A collapsed boundary: as fsp_mask_tessellate, a direction from inside. */
                n[0] = n[1] = 0;
                n[2] = 1;
            }
            for (d = 0; d < 3; d++) {
                out->positions[3 * v + (size_t)d] = (float)p[d];
                out->normals[3 * v + (size_t)d] = (float)n[d];
            }
            out->texcoords[2 * v] = (float)p[3];
            out->texcoords[2 * v + 1] = (float)p[4];
            out->params[2 * v] = (float)u;
            out->params[2 * v + 1] = (float)w;
        }
    }
}

int fspi_render_tess_indices(uint32_t *idx, int nu, int nw)
{
    int i, j, tris = 0;
    for (i = 0; i + 1 < nu; i++)
        for (j = 0; j + 1 < nw; j++) {
            uint32_t a = (uint32_t)(i * nw + j), b = a + (uint32_t)nw, c = a + 1, d = b + 1;
            idx[3 * tris + 0] = a;
            idx[3 * tris + 1] = b;
            idx[3 * tris + 2] = c;
            tris++;
            idx[3 * tris + 0] = b;
            idx[3 * tris + 1] = d;
            idx[3 * tris + 2] = c;
            tris++;
        }
    return tris;
}
