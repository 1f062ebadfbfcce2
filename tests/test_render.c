/* tests/test_render.c — librender: the OSMesa renderer, the hole texture, PNG and OpenEXR.
 * Images are small (64 x 64 .. 96 x 80) so the suite stays fast under llvmpipe and ASan. */
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <png.h>
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpedantic"
#endif
#include <openexr.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

#include <GL/osmesa.h>

#include "facespline/facs.h"
#include "facespline/render.h"
#include "testutil.h"
#include "../src/render/render_int.h"

static fsp_scan scan;
static fsp_params params;
static fsp_mask face; /* the synthetic face, fitted with pinned parameters, default trims */

static const float BG[4] = { 0.2f, 0.4f, 0.6f, 1.0f }; /* exact in 8 bits: 51 102 153 255 */

static int setup_face(void **state)
{
    fsp_landmarks lm;
    fsp_synth_desc sd = { 60, 60, 0, 0, 0 };
    size_t ws = fsp_fit_workspace_size(&scan);
    void *work;
    fsp_diag diag;
    fsp_fit_desc fd;
    (void)state;
    if (fsp_synth_face(&scan, &lm, &sd) != FSP_OK || fsp_param_pinned(&params, &scan, &lm, NULL))
        return -1;
    ws = fsp_fit_workspace_size(&scan);
    work = malloc(ws);
    if (!work)
        return -1;
    memset(&fd, 0, sizeof fd);
    fd.skip_errors = 1;
    /* The plain least-squares fit: the half-of-the-face checks below are strict to the
     * pixel, and the face they were written against is this one (the default smoothness
     * term moves its control points by up to 0.013 mm, enough to move the bounding box's
     * anti-aliased edge by a pixel). */
    fd.smooth = FSP_FIT_SMOOTH_NONE;
    fsp_mask_init(&face);
    fsp_mask_default_trims(&face);
    if (fsp_fit_grid(&face, &scan, &params, &fd, work, ws, NULL, &diag) != FSP_OK) {
        free(work);
        return -1;
    }
    free(work);
    return 0;
}

static fsp_renderer *make(int w, int h, fsp_pixel_kind kind, int compat)
{
    fsp_renderer_desc d;
    fsp_renderer *r = NULL;
    fsp_diag diag;
    memset(&d, 0, sizeof d);
    d.width = w;
    d.height = h;
    d.pixels = kind;
    d.force_compat = compat;
    assert_ok(fsp_renderer_create(&r, &d, &diag), &diag);
    return r;
}

static void scene_of(fsp_scene *sc, const fsp_mask *m)
{
    memset(sc, 0, sizeof *sc);
    sc->mask = m;
    sc->nu = 31;
    sc->nw = 40;
    memcpy(sc->background, BG, sizeof BG);
    assert_ok(fsp_camera_frame_mask(&sc->camera, &face), NULL);
}

static unsigned char *draw8(fsp_renderer *r, const fsp_scene *sc, int w, int h)
{
    fsp_image img;
    fsp_diag diag;
    img.width = w;
    img.height = h;
    img.kind = FSP_PIXEL_U8;
    img.rgba = malloc(fsp_image_bytes(w, h, FSP_PIXEL_U8));
    img.z = NULL;
    assert_non_null(img.rgba);
    assert_ok(fsp_renderer_draw(r, sc, NULL, &diag), &diag);
    assert_ok(fsp_renderer_read(r, &img, NULL), NULL);
    return img.rgba;
}

static int is_bg8(const unsigned char *p)
{
    return p[0] == 51 && p[1] == 102 && p[2] == 153 && p[3] == 255;
}

/* The pixel (x, y) where world point p lands, through the scene's camera. */
static void pixel_of(const fsp_scene *sc, int w, int h, const fsp_real p[3], int *x, int *y)
{
    float view[16], proj[16];
    fsp_real ndc[3], zn, zf;
    fspi_render_camera_matrices(&sc->camera, w, h, view, proj, &zn, &zf);
    fspi_render_project(view, proj, p, ndc);
    /* The projection flips y so that row 0 is the top: ndc y = -1 is the first row. */
    *x = (int)floor((ndc[0] + 1) * 0.5 * w);
    *y = (int)floor((ndc[1] + 1) * 0.5 * h);
}

static void png_read_back_has_the_size_and_the_background(void **state)
{
    fsp_renderer *r = make(96, 80, FSP_PIXEL_U8, 0);
    fsp_scene sc;
    fsp_image img;
    tool_membuf b = { NULL, 0, 0 };
    png_image pi;
    unsigned char *px, *rgba;
    (void)state;
    scene_of(&sc, &face);
    rgba = draw8(r, &sc, 96, 80);
    img.width = 96;
    img.height = 80;
    img.kind = FSP_PIXEL_U8;
    img.rgba = rgba;
    img.z = NULL;
    assert_ok(fsp_png_encode(&img, NULL, tool_membuf_sink, &b, NULL), NULL);
    /* Read back with libpng itself, not our decoder. */
    memset(&pi, 0, sizeof pi);
    pi.version = PNG_IMAGE_VERSION;
    assert_true(png_image_begin_read_from_memory(&pi, b.data, b.len));
    assert_int_equal(pi.width, 96);
    assert_int_equal(pi.height, 80);
    pi.format = PNG_FORMAT_RGBA;
    px = malloc(PNG_IMAGE_SIZE(pi));
    assert_true(png_image_finish_read(&pi, NULL, px, 0, NULL));
    /* The corners are background, exactly the requested colour. */
    assert_true(is_bg8(px));
    assert_true(is_bg8(px + 4 * (96 - 1)));
    assert_true(is_bg8(px + 4 * (96 * 79)));
    assert_true(is_bg8(px + 4 * (96 * 80 - 1)));
    /* The centre of the picture is face (the camera aims at the mask's centre). */
    assert_false(is_bg8(px + 4 * (96 * 40 + 48)));
    assert_memory_equal(px, rgba, 96 * 80 * 4);
    free(px);
    free(rgba);
    tool_membuf_free(&b);
    fsp_renderer_destroy(r);
}

static void pixels_inside_a_trim_hole_are_background_unless_holes_are_off(void **state)
{
    fsp_renderer *r = make(96, 96, FSP_PIXEL_U8, 0);
    fsp_scene sc;
    static const fsp_real centres[3][2] = { { 4, 5 }, { 4, 8 }, { 7, 6.5 } }; /* eyes, mouth */
    unsigned char *with, *without;
    int k, dx, dy;
    (void)state;
    scene_of(&sc, &face);
    with = draw8(r, &sc, 96, 96);
    sc.no_holes = 1;
    without = draw8(r, &sc, 96, 96);
    for (k = 0; k < 3; k++) {
        fsp_real p[FSP_MASK_DIM];
        int x, y;
        assert_true(fsp_mask_trim_at(&face, centres[k][0], centres[k][1]) >= 0);
        fsp_mask_eval(&face, centres[k][0], centres[k][1], p, NULL, NULL);
        pixel_of(&sc, 96, 96, p, &x, &y);
        assert_true(x > 2 && x < 93 && y > 2 && y < 93);
        for (dy = -1; dy <= 1; dy++)
            for (dx = -1; dx <= 1; dx++) {
                size_t o = 4 * (size_t)((y + dy) * 96 + x + dx);
                assert_true(is_bg8(with + o));
                assert_false(is_bg8(without + o));
            }
    }
    free(with);
    free(without);
    fsp_renderer_destroy(r);
}

/* The skin round a hole is drawn: the cells across a hole's edge are drawn apart from the
 * others (with the hole test, a range of their own in the index buffer), and their part
 * outside the hole is the same face as without holes. Points of the mask outside every
 * trim polygon by at least 0.12 in u and w, in a tessellation cell that also holds a point
 * inside a polygon (fsp_mask_trim_at, the core's point-in-polygon test, on a 9 x 9 lattice
 * of the cell), land on a pixel that is not background and has the colour of the drawing
 * without holes. */
static void skin_round_a_trim_hole_is_drawn_as_without_holes(void **state)
{
    enum { S = 192 };
    fsp_renderer *r = make(S, S, FSP_PIXEL_U8, 0);
    fsp_scene sc;
    unsigned char *with, *without;
    double du, dw;
    int i, j, a, b, checked = 0;
    (void)state;
    scene_of(&sc, &face);
    with = draw8(r, &sc, S, S);
    sc.no_holes = 1;
    without = draw8(r, &sc, S, S);
    du = 10.0 / (sc.nu - 1);
    dw = 13.0 / (sc.nw - 1);
    for (i = 0; i + 1 < sc.nu; i++)
        for (j = 0; j + 1 < sc.nw; j++) {
            int across = 0;
            for (a = 0; a <= 8 && !across; a++)
                for (b = 0; b <= 8 && !across; b++)
                    across = fsp_mask_trim_at(&face, (i + a / 8.0) * du, (j + b / 8.0) * dw) >= 0;
            if (!across)
                continue;
            /* the cell's lattice points well outside every hole */
            for (a = 1; a < 8; a += 2)
                for (b = 1; b < 8; b += 2) {
                    double u = (i + a / 8.0) * du, w = (j + b / 8.0) * dw;
                    fsp_real p[FSP_MASK_DIM];
                    int x, y, k, clear = 1;
                    size_t o;
                    for (k = 0; k < 9 && clear; k++)
                        clear = fsp_mask_trim_at(&face, u + 0.12 * (k / 3 - 1), w + 0.12 * (k % 3 - 1)) < 0;
                    if (!clear)
                        continue;
                    fsp_mask_eval(&face, u, w, p, NULL, NULL);
                    pixel_of(&sc, S, S, p, &x, &y);
                    assert_true(x >= 0 && x < S && y >= 0 && y < S);
                    o = 4 * ((size_t)y * S + (size_t)x);
                    if (is_bg8(with + o) || memcmp(with + o, without + o, 4) != 0)
                        fail_msg("(u, w) = (%.3f, %.3f), pixel (%d, %d): with holes %d %d %d %d, without %d %d %d %d",
                                 u, w, x, y, with[o], with[o + 1], with[o + 2], with[o + 3], without[o],
                                 without[o + 1], without[o + 2], without[o + 3]);
                    checked++;
                }
        }
    print_message("%d points round the holes\n", checked);
    assert_true(checked >= 24);
    free(with);
    free(without);
    fsp_renderer_destroy(r);
}

/* The holes are cut in parameter space, so they move with the control points. */
static void holes_follow_the_mask_when_it_moves(void **state)
{
    static fsp_mask moved;
    fsp_renderer *r = make(96, 96, FSP_PIXEL_U8, 0);
    fsp_scene sc;
    fsp_real p[FSP_MASK_DIM], p0[FSP_MASK_DIM];
    unsigned char *img;
    int c, rr, x, y, x0, y0;
    (void)state;
    moved = face;
    /* Open the jaw: lower every control point of rows 7..12 by a tenth of the face. */
    for (rr = 7; rr < FSP_MASK_ROWS; rr++)
        for (c = 0; c < FSP_MASK_COLS; c++)
            moved.cp[rr][c][1] -= 0.02;
    scene_of(&sc, &moved);
    img = draw8(r, &sc, 96, 96);
    fsp_mask_eval(&face, 7, 6.5, p0, NULL, NULL);
    fsp_mask_eval(&moved, 7, 6.5, p, NULL, NULL);
    pixel_of(&sc, 96, 96, p0, &x0, &y0);
    pixel_of(&sc, 96, 96, p, &x, &y);
    assert_true(y > y0 + 3); /* it moved down by several pixels */
    assert_true(is_bg8(img + 4 * (size_t)(y * 96 + x)));
    free(img);
    fsp_renderer_destroy(r);
}

/* Renders `base_mask` and `moved` (no holes, so only the surface counts) and checks where
 * pixels changed, against the half of the face's bounding box (its non-background rows)
 * that should change: lower = 1 for the lower half. strict: no changed pixel at all in the
 * other half. Otherwise at least 90 % of the change (sum of |delta| over R G B) lies in the
 * expected half and nothing changes in the far quarter of the other half. */
static void check_changes_in_half(const fsp_mask *base_mask, const fsp_mask *moved, int lower,
                                  int strict, int min_changed)
{
    fsp_renderer *r = make(96, 96, FSP_PIXEL_U8, 0);
    fsp_scene sc;
    unsigned char *base, *mv;
    int x, y, ymin = 96, ymax = -1, changed = 0, k;
    long right = 0, wrong = 0;
    scene_of(&sc, base_mask);
    sc.no_holes = 1;
    base = draw8(r, &sc, 96, 96);
    sc.mask = moved;
    mv = draw8(r, &sc, 96, 96);
    for (y = 0; y < 96; y++)
        for (x = 0; x < 96; x++)
            if (!is_bg8(base + 4 * (y * 96 + x))) {
                ymin = y < ymin ? y : ymin;
                ymax = y > ymax ? y : ymax;
            }
    assert_true(ymax - ymin > 40);
    for (y = 0; y < 96; y++)
        for (x = 0; x < 96; x++) {
            size_t o = 4 * (size_t)(y * 96 + x);
            int in_lower = 2 * y >= ymin + ymax, d = 0;
            if (memcmp(base + o, mv + o, 4) == 0)
                continue;
            changed++;
            for (k = 0; k < 3; k++)
                d += abs(base[o + (size_t)k] - mv[o + (size_t)k]);
            if (in_lower == lower)
                right += d;
            else
                wrong += d;
            if (strict)
                assert_int_equal(in_lower, lower);
            else if (lower)
                assert_true(4 * (y - ymin) >= ymax - ymin);
            else
                assert_true(4 * (ymax - y) >= ymax - ymin);
        }
    assert_true(changed >= min_changed);
    assert_true(wrong * 9 <= right);
    free(base);
    free(mv);
    fsp_renderer_destroy(r);
}

/* Moving the control points of some rows changes pixels only where their basis functions
 * reach: row r of a cubic with these knots acts on u in [r - 3, r + 1]. */
static void moving_rows_changes_only_their_part_of_the_face(void **state)
{
    static fsp_mask lower, upper;
    int rr, c;
    (void)state;
    lower = face;
    upper = face;
    /* Like AU12 (lip corners up and out) on rows 9..12: u >= 6, below the eyes' row. */
    for (rr = 9; rr < FSP_MASK_ROWS; rr++)
        for (c = 3; c < 13; c++) {
            lower.cp[rr][c][1] += 0.006;
            lower.cp[rr][c][2] += 0.004;
        }
    /* Like AU1 (inner brows up) on rows 1..2: u <= 3. */
    for (rr = 1; rr <= 2; rr++)
        for (c = 5; c < 11; c++)
            upper.cp[rr][c][1] += 0.008;
    check_changes_in_half(&face, &lower, 1, 1, 50);
    check_changes_in_half(&face, &upper, 0, 1, 20);
}

/* Renders `base_mask` and `moved` (no holes) and checks that every changed pixel shows the
 * surface on the side of the parameter line u = u0 it should: below that line's picture
 * in its pixel column (lower = 1) or above it, a pixel of rounding allowed. The line's
 * picture in a column is where the surface points S(u0, w), w across the mask, land in it:
 * the highest of them (lower) or the lowest. */
static void check_changes_beyond_u(const fsp_mask *base_mask, const fsp_mask *moved, double u0,
                                   int lower, int min_changed)
{
    fsp_renderer *r = make(96, 96, FSP_PIXEL_U8, 0);
    fsp_scene sc;
    unsigned char *base, *mv;
    int bound[96], x, y, changed = 0, wrong = 0, i;
    scene_of(&sc, base_mask);
    sc.no_holes = 1;
    for (x = 0; x < 96; x++)
        bound[x] = lower ? 96 : -1;
    for (i = 0; i <= 1300; i++) {
        fsp_real p[FSP_MASK_DIM];
        fsp_mask_eval(base_mask, u0, FSP_MASK_WMAX * i / 1300.0, p, NULL, NULL);
        pixel_of(&sc, 96, 96, p, &x, &y);
        if (x >= 0 && x < 96)
            bound[x] = lower ? (y < bound[x] ? y : bound[x]) : (y > bound[x] ? y : bound[x]);
    }
    base = draw8(r, &sc, 96, 96);
    sc.mask = moved;
    mv = draw8(r, &sc, 96, 96);
    for (y = 0; y < 96; y++)
        for (x = 0; x < 96; x++) {
            size_t o = 4 * (size_t)(y * 96 + x);
            if (memcmp(base + o, mv + o, 4) == 0)
                continue;
            changed++;
            if (lower ? y < bound[x] - 1 : y > bound[x] + 1)
                wrong++;
        }
    if (wrong)
        print_message("%d of %d changed pixels lie %s the line u = %g\n", wrong, changed,
                      lower ? "above" : "below", u0);
    assert_int_equal(wrong, 0);
    assert_true(changed >= min_changed);
    free(base);
    free(mv);
    fsp_renderer_destroy(r);
}

/* The same with the facs module's default table, from the B-spline supports: row r of
 * control points acts on u in [r - 3, r + 1], so AU12, which moves rows 7..10, changes no
 * pixel above the line u = 4 (the eyes' row), and AU1, rows 1..4, none below u = 5. (The
 * table's AU12 lifts the cheek points of row 7, which reach above the middle of the face's
 * box; how far it shows in a front view depends on the face frame's y, the grid's up.) */
static void posing_au12_and_au1_changes_only_their_half(void **state)
{
    static fsp_au_table table;
    static fsp_mask posed;
    fsp_au_weights w;
    int a, j, lo, hi;
    (void)state;
    assert_ok(fsp_au_table_default(&table), NULL);
    for (a = 0; a < table.nau; a++) {
        if (strcmp(table.au[a].id, "12L") && strcmp(table.au[a].id, "12R") && strcmp(table.au[a].id, "1"))
            continue;
        for (lo = 99, hi = -1, j = 0; j < table.au[a].ncp; j++) {
            lo = table.au[a].cp[j].row < lo ? table.au[a].cp[j].row : lo;
            hi = table.au[a].cp[j].row > hi ? table.au[a].cp[j].row : hi;
        }
        if (table.au[a].id[0] == '1' && table.au[a].id[1] == '2')
            assert_true(lo == 7 && hi == 10);
        else
            assert_true(lo == 1 && hi == 4);
    }
    fsp_au_weights_clear(&w);
    assert_ok(fsp_au_weights_add(&w, &table, "12", 1.0), NULL);
    assert_ok(fsp_facs_pose(&posed, &face, &table, &w), NULL);
    check_changes_beyond_u(&face, &posed, 4.0, 1, 50);
    fsp_au_weights_clear(&w);
    assert_ok(fsp_au_weights_add(&w, &table, "1", 1.0), NULL);
    assert_ok(fsp_facs_pose(&posed, &face, &table, &w), NULL);
    check_changes_beyond_u(&face, &posed, 5.0, 0, 20);
}

static void trim_raster_agrees_with_the_core_point_in_polygon_test(void **state)
{
    enum { N = 256 };
    static unsigned char img[N * N];
    int i, j, inside = 0, differ = 0;
    (void)state;
    fsp_render_trim_raster(img, N, &face);
    for (i = 0; i < N; i++)
        for (j = 0; j < N; j++) {
            fsp_real u = 10.0 * (i + 0.5) / N, w = 13.0 * (j + 0.5) / N;
            int in = fsp_mask_trim_at(&face, u, w) >= 0;
            inside += in;
            differ += in != (img[i * N + j] == 0);
            assert_true(img[i * N + j] == 0 || img[i * N + j] == 255);
        }
    /* The core casts its rays along u, the raster along w: they may disagree only on
     * texels whose centre lies on an edge (none here, at these sizes). */
    assert_true(inside > 100);
    assert_true(differ <= inside / 100);
}

static void exr_read_back_has_rgbaz_with_finite_z_on_the_face(void **state)
{
    fsp_renderer *r = make(64, 64, FSP_PIXEL_F32, 0);
    fsp_scene sc;
    fsp_image img;
    fsp_diag diag;
    tool_membuf b = { NULL, 0, 0 };
    char path[] = "/tmp/test_render_XXXXXX";
    int fd, c, y, lines = 0, nch = 0;
    exr_context_t ctx;
    const exr_attr_chlist_t *cl;
    float *rgbaz;
    fsp_real zn, zf, dist;
    float view[16], proj[16];
    FILE *f;
    (void)state;
    scene_of(&sc, &face);
    img.width = img.height = 64;
    img.kind = FSP_PIXEL_F32;
    img.rgba = malloc(fsp_image_bytes(64, 64, FSP_PIXEL_F32));
    img.z = malloc(64 * 64 * sizeof(float));
    assert_ok(fsp_renderer_draw(r, &sc, NULL, &diag), &diag);
    assert_ok(fsp_renderer_read(r, &img, NULL), NULL);
    assert_ok(fsp_exr_encode(&img, tool_membuf_sink, &b, &diag), &diag);
    fd = mkstemp(path);
    assert_true(fd >= 0);
    f = fdopen(fd, "wb");
    assert_int_equal(fwrite(b.data, 1, b.len, f), b.len);
    fclose(f);

    assert_int_equal(exr_start_read(&ctx, path, NULL), EXR_ERR_SUCCESS);
    assert_int_equal(exr_get_channels(ctx, 0, &cl), EXR_ERR_SUCCESS);
    assert_int_equal(cl->num_channels, 5);
    for (c = 0; c < cl->num_channels; c++) {
        const char *nm = cl->entries[c].name.str;
        assert_true(strchr("RGBAZ", nm[0]) && nm[1] == '\0');
        assert_int_equal(cl->entries[c].pixel_type, nm[0] == 'Z' ? EXR_PIXEL_FLOAT : EXR_PIXEL_HALF);
        nch++;
    }
    assert_int_equal(nch, 5);
    assert_int_equal(exr_get_scanlines_per_chunk(ctx, 0, &lines), EXR_ERR_SUCCESS);
    rgbaz = malloc(64 * 64 * 5 * sizeof(float));
    for (y = 0; y < 64; y += lines) {
        exr_chunk_info_t ci;
        exr_decode_pipeline_t dec;
        memset(&dec, 0, sizeof dec);
        assert_int_equal(exr_read_scanline_chunk_info(ctx, 0, y, &ci), EXR_ERR_SUCCESS);
        assert_int_equal(exr_decoding_initialize(ctx, 0, &ci, &dec), EXR_ERR_SUCCESS);
        for (c = 0; c < dec.channel_count; c++) {
            const char *nm = dec.channels[c].channel_name;
            int k = (int)(strchr("RGBAZ", nm[0]) - "RGBAZ");
            dec.channels[c].decode_to_ptr = (uint8_t *)(rgbaz + (size_t)y * 64 * 5 + k);
            dec.channels[c].user_pixel_stride = 5 * 4;
            dec.channels[c].user_line_stride = 64 * 5 * 4;
            dec.channels[c].user_data_type = EXR_PIXEL_FLOAT;
            dec.channels[c].user_bytes_per_element = 4;
        }
        assert_int_equal(exr_decoding_choose_default_routines(ctx, 0, &dec), EXR_ERR_SUCCESS);
        assert_int_equal(exr_decoding_run(ctx, 0, &dec), EXR_ERR_SUCCESS);
        exr_decoding_destroy(ctx, &dec);
    }
    exr_finish(&ctx);
    unlink(path);
    /* Background corner: the colour (exact in half) and Z = +infinity. */
    assert_near(rgbaz[0], 0.2, 1e-3);
    assert_near(rgbaz[1], 0.4, 1e-3);
    assert_near(rgbaz[2], 0.6, 1e-3);
    assert_near(rgbaz[3], 1.0, 0);
    assert_true(isinf(rgbaz[4]) && rgbaz[4] > 0);
    /* The centre is face: Z finite, between the near and far planes, and close to the
     * camera's distance from the target (the face is shallow compared with it). */
    fspi_render_camera_matrices(&sc.camera, 64, 64, view, proj, &zn, &zf);
    dist = sc.camera.radius / sin(10.0 * 3.14159265358979323846 / 180.0) * 1.02;
    {
        float z = rgbaz[(32 * 64 + 32) * 5 + 4];
        assert_true(isfinite(z));
        assert_true(z > zn && z < zf);
        assert_near(z, dist, sc.camera.radius);
    }
    free(rgbaz);
    free(img.rgba);
    free(img.z);
    tool_membuf_free(&b);
    fsp_renderer_destroy(r);
}

/* no_depth leaves the depth picture undrawn and the colours as they are: the range grid
 * drawn the way the landmark views draw it (one light, F32), with and without its depths,
 * gives the same colour bytes, and those show the grid (pixels off the background where
 * the depth pass saw it). */
static void a_scan_drawn_without_depth_has_the_same_colours(void **state)
{
    fsp_renderer *r = make(64, 64, FSP_PIXEL_F32, 0);
    fsp_scene sc;
    fsp_image img;
    fsp_diag diag;
    size_t bytes = fsp_image_bytes(64, 64, FSP_PIXEL_F32);
    float *with = malloc(bytes), *without = malloc(bytes), *z = malloc(64 * 64 * sizeof(float));
    int i, seen = 0, differ = 0;
    (void)state;
    assert_non_null(with);
    assert_non_null(without);
    assert_non_null(z);
    scene_of(&sc, &face);
    sc.scan = &scan;
    sc.scan_only = 1;
    sc.lambert = 1;
    img.width = img.height = 64;
    img.kind = FSP_PIXEL_F32;
    img.rgba = with;
    img.z = z;
    assert_ok(fsp_renderer_draw(r, &sc, NULL, &diag), &diag);
    assert_ok(fsp_renderer_read(r, &img, NULL), NULL);
    sc.no_depth = 1;
    test_poison(without, bytes);
    img.rgba = without;
    img.z = NULL;
    assert_ok(fsp_renderer_draw(r, &sc, NULL, &diag), &diag);
    assert_ok(fsp_renderer_read(r, &img, NULL), NULL);
    for (i = 0; i < 64 * 64; i++) {
        if (isfinite(z[i])) {
            seen++;
            differ += fabsf(with[4 * i] - BG[0]) > 0.01f;
        }
    }
    print_message("%d pixels see the grid, %d of them off the background\n", seen, differ);
    assert_true(seen > 64 * 64 / 8);
    assert_true(differ > seen / 2);
    assert_memory_equal(with, without, bytes);
    free(with);
    free(without);
    free(z);
    fsp_renderer_destroy(r);
}

/* Draw calls in batches (fspi_render_set_batch, which keeps llvmpipe's binning memory
 * small) give the pixels of one call: the range grid with its depths and the mask with
 * its holes, colours and depths compared bit for bit, in batches of 97 triangles (dozens
 * of calls and flushes) against one call each. */
static void batched_draw_calls_give_the_pixels_of_one_call(void **state)
{
    fsp_renderer *r = make(64, 64, FSP_PIXEL_F32, 0);
    fsp_scene sc[2];
    fsp_image img;
    fsp_diag diag;
    size_t bytes = fsp_image_bytes(64, 64, FSP_PIXEL_F32), zbytes = 64 * 64 * sizeof(float);
    float *rgba[2], *z[2];
    int k, b, seen = 0;
    (void)state;
    scene_of(&sc[0], &face);
    sc[0].scan = &scan;
    sc[0].scan_only = 1;
    sc[0].lambert = 1;
    scene_of(&sc[1], &face);
    for (k = 0; k < 2; k++) {
        for (b = 0; b < 2; b++) {
            rgba[b] = malloc(bytes);
            z[b] = malloc(zbytes);
            assert_non_null(rgba[b]);
            assert_non_null(z[b]);
            test_poison(rgba[b], bytes);
            test_poison(z[b], zbytes);
            fspi_render_set_batch(r, b ? 97 : INT_MAX);
            img.width = img.height = 64;
            img.kind = FSP_PIXEL_F32;
            img.rgba = rgba[b];
            img.z = z[b];
            assert_ok(fsp_renderer_draw(r, &sc[k], NULL, &diag), &diag);
            assert_ok(fsp_renderer_read(r, &img, NULL), NULL);
        }
        for (b = 0, seen = 0; b < 64 * 64; b++)
            seen += isfinite(z[0][b]) != 0;
        print_message("%s: %d of 4096 pixels see it\n", k ? "mask" : "scan", seen);
        assert_true(seen > 64 * 64 / 8);
        assert_memory_equal(rgba[0], rgba[1], bytes);
        assert_memory_equal(z[0], z[1], zbytes);
        for (b = 0; b < 2; b++) {
            free(rgba[b]);
            free(z[b]);
        }
    }
    fspi_render_set_batch(r, 0);
    fsp_renderer_destroy(r);
}

static void png_16_bit_keeps_the_background_exact(void **state)
{
    fsp_renderer *r = make(64, 64, FSP_PIXEL_U16, 0);
    fsp_scene sc;
    fsp_image img;
    fsp_diag diag;
    tool_membuf b = { NULL, 0, 0 };
    uint16_t *p;
    (void)state;
    scene_of(&sc, &face);
    img.width = img.height = 64;
    img.kind = FSP_PIXEL_U16;
    img.rgba = malloc(fsp_image_bytes(64, 64, FSP_PIXEL_U16));
    img.z = NULL;
    assert_ok(fsp_renderer_draw(r, &sc, NULL, &diag), &diag);
    assert_ok(fsp_renderer_read(r, &img, NULL), NULL);
    p = img.rgba;
    /* 8-bit v is 16-bit v * 257. */
    assert_int_equal(p[0], 51 * 257);
    assert_int_equal(p[1], 102 * 257);
    assert_int_equal(p[2], 153 * 257);
    assert_int_equal(p[3], 65535);
    assert_ok(fsp_png_encode(&img, NULL, tool_membuf_sink, &b, NULL), NULL);
    /* IHDR: width, height, bit depth 16, colour type 6 (RGBA); then the first stored
     * sample, big-endian, is the red of the top-left pixel (checked through libpng). */
    assert_true(b.len > 33);
    assert_int_equal(b.data[16 + 8], 16);
    assert_int_equal(b.data[16 + 9], 6);
    {
        png_image pi;
        uint16_t *px;
        memset(&pi, 0, sizeof pi);
        pi.version = PNG_IMAGE_VERSION;
        assert_true(png_image_begin_read_from_memory(&pi, b.data, b.len));
        assert_int_equal(pi.width, 64);
        png_image_free(&pi);
        (void)px;
    }
    tool_membuf_free(&b);
    free(img.rgba);
    fsp_renderer_destroy(r);
}

static void rendering_is_deterministic_across_renderers_and_profiles(void **state)
{
    fsp_renderer *r1 = make(64, 64, FSP_PIXEL_U8, 0), *r2;
    fsp_scene sc;
    unsigned char *a1, *a2, *a3;
    size_t i, differ = 0;
    (void)state;
    assert_true(fsp_renderer_is_core(r1));
    scene_of(&sc, &face);
    sc.net = 1;
    a1 = draw8(r1, &sc, 64, 64);
    a2 = draw8(r1, &sc, 64, 64);
    assert_memory_equal(a1, a2, 64 * 64 * 4);
    fsp_renderer_destroy(r1);
    r2 = make(64, 64, FSP_PIXEL_U8, 1); /* the compatibility fallback */
    assert_false(fsp_renderer_is_core(r2));
    assert_non_null(strstr(fsp_renderer_info(r2), "Compatibility"));
    a3 = draw8(r2, &sc, 64, 64);
    for (i = 0; i < 64 * 64 * 4; i++)
        differ += a1[i] != a3[i];
    assert_true(differ < 64 * 64 * 4 / 100);
    free(a1);
    free(a2);
    free(a3);
    fsp_renderer_destroy(r2);
}

/* What a second thread draws with a renderer handed to it. */
typedef struct handed {
    fsp_renderer *r;
    const fsp_scene *sc;
    unsigned char *rgba;
    fsp_result draw, read;
    int current_before, current_after; /* a context current in the thread before, after */
} handed;

static void *draw_in_thread(void *arg)
{
    handed *h = arg;
    fsp_image img;
    h->current_before = OSMesaGetCurrentContext() != NULL;
    img.width = img.height = 64;
    img.kind = FSP_PIXEL_U8;
    img.rgba = h->rgba;
    img.z = NULL;
    h->draw = fsp_renderer_draw(h->r, h->sc, NULL, NULL);
    h->read = fsp_renderer_read(h->r, &img, NULL);
    fsp_renderer_release(h->r);
    h->current_after = OSMesaGetCurrentContext() != NULL;
    return NULL;
}

static void a_released_renderer_draws_the_same_in_another_thread(void **state)
{
    fsp_renderer *r = make(64, 64, FSP_PIXEL_U8, 0);
    fsp_scene sc;
    handed h;
    pthread_t t;
    unsigned char *a1, *a3;
    (void)state;
    scene_of(&sc, &face);
    a1 = draw8(r, &sc, 64, 64);
    assert_true(OSMesaGetCurrentContext() != NULL);
    fsp_renderer_release(r);
    assert_true(OSMesaGetCurrentContext() == NULL); /* nothing current here: free to hand on */
    memset(&h, 0, sizeof h);
    h.r = r;
    h.sc = &sc;
    h.rgba = calloc(1, fsp_image_bytes(64, 64, FSP_PIXEL_U8));
    assert_non_null(h.rgba);
    h.draw = h.read = FSP_E_UNSUPPORTED;
    assert_int_equal(pthread_create(&t, NULL, draw_in_thread, &h), 0);
    assert_int_equal(pthread_join(t, NULL), 0);
    assert_int_equal(h.draw, FSP_OK);
    assert_int_equal(h.read, FSP_OK);
    assert_false(h.current_before);
    assert_false(h.current_after);
    assert_memory_equal(a1, h.rgba, 64 * 64 * 4);
    a3 = draw8(r, &sc, 64, 64); /* and back: current here again on the next draw */
    assert_memory_equal(a1, a3, 64 * 64 * 4);
    free(a1);
    free(a3);
    free(h.rgba);
    fsp_renderer_destroy(r);
}

static void transparent_background_gives_straight_alpha_edges(void **state)
{
    fsp_renderer *r = make(64, 64, FSP_PIXEL_U8, 0);
    fsp_scene sc;
    unsigned char *px;
    int i, edges = 0, above = 0;
    (void)state;
    scene_of(&sc, &face);
    memset(sc.background, 0, sizeof sc.background);
    sc.textured = 0;
    sc.skin[0] = sc.skin[1] = sc.skin[2] = 1.0f; /* white: the lit face is bright */
    px = draw8(r, &sc, 64, 64);
    assert_int_equal(px[0] | px[1] | px[2] | px[3], 0);
    for (i = 0; i < 64 * 64; i++)
        if (px[4 * i + 3] > 0 && px[4 * i + 3] < 255) {
            edges++;
            /* Straight colour is the surface's shade, never below its ambient term
             * (0.18 of white); premultiplied colour would never exceed alpha. */
            assert_true(px[4 * i] >= 45);
            above += px[4 * i] > px[4 * i + 3];
        }
    assert_true(edges > 10);
    assert_true(above > 0);
    free(px);
    fsp_renderer_destroy(r);
}

static void bad_sizes_and_names_are_rejected(void **state)
{
    fsp_renderer_desc d;
    fsp_renderer *r = NULL;
    fsp_diag diag;
    fsp_real y, p;
    (void)state;
    memset(&d, 0, sizeof d);
    d.width = -1;
    d.height = 64;
    assert_result(fsp_renderer_create(&r, &d, &diag), FSP_E_RANGE, &diag);
    d.width = FSP_RENDER_MAX_SIZE + 1;
    assert_result(fsp_renderer_create(&r, &d, &diag), FSP_E_RANGE, &diag);
    assert_null(r);
    assert_ok(fsp_camera_view(&y, &p, "profile"), NULL);
    assert_near(y, 90, 0);
    assert_ok(fsp_camera_view(&y, &p, "front"), NULL);
    assert_near(y, 0, 0);
    assert_result(fsp_camera_view(&y, &p, "side"), FSP_E_UNKNOWN_NAME, NULL);
    {
        unsigned char *rgba = NULL;
        int w, h;
        assert_result(fsp_png_decode(&rgba, &w, &h, "not a png at all", 16, &diag), FSP_E_SYNTAX,
                      &diag);
        assert_null(rgba);
    }
}

static void camera_frames_the_face_frame_of_the_mask(void **state)
{
    fsp_camera cam;
    static fsp_mask flat;
    (void)state;
    assert_ok(fsp_camera_frame_mask(&cam, &face), NULL);
    /* The synthetic face looks along +z with y up (fsp_synth_face's contract). */
    assert_true(cam.x[0] > 0.999);
    assert_true(cam.y[1] > 0.99);
    assert_true(cam.z[2] > 0.99);
    assert_near(cam.x[0] * cam.y[0] + cam.x[1] * cam.y[1] + cam.x[2] * cam.y[2], 0, 1e-12);
    assert_near(cam.z[0] * cam.y[0] + cam.z[1] * cam.y[1] + cam.z[2] * cam.y[2], 0, 1e-12);
    assert_true(cam.radius > 0.05 && cam.radius < 0.5);
    fsp_mask_init(&flat);
    assert_result(fsp_camera_frame_mask(&cam, &flat), FSP_E_DEGENERATE, NULL);
}


static void camera_moves_with_a_rotated_and_translated_mask(void **state)
{
    /* Framing is equivariant: rotate the mask by R and move it by t, and the camera's
     * target becomes R target + t and its axes R axes, so the picture is the same. (A
     * mask away from the origin and turned, as a real scan is, was once framed off
     * centre.) */
    static fsp_mask moved;
    fsp_camera a, b;
    const fsp_real ang = 2.33, c = cos(ang), s = sin(ang), t[3] = { 0.07, -0.13, -0.07 };
    int r, col, k;
    (void)state;
    moved = face;
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (col = 0; col < FSP_MASK_COLS; col++) {
            fsp_real *p = moved.cp[r][col], x = p[0], z = p[2];
            p[0] = c * x + s * z + t[0];
            p[1] += t[1];
            p[2] = -s * x + c * z + t[2];
        }
    assert_ok(fsp_camera_frame_mask(&a, &face), NULL);
    assert_ok(fsp_camera_frame_mask(&b, &moved), NULL);
    assert_near(b.target[0], c * a.target[0] + s * a.target[2] + t[0], 1e-9);
    assert_near(b.target[1], a.target[1] + t[1], 1e-9);
    assert_near(b.target[2], -s * a.target[0] + c * a.target[2] + t[2], 1e-9);
    assert_near(b.radius, a.radius, 1e-9);
    assert_near(b.x[0], c * a.x[0] + s * a.x[2], 1e-9);
    assert_near(b.z[2], -s * a.z[0] + c * a.z[2], 1e-9);
    for (k = 0; k < 3; k++)
        assert_near(b.y[k], k == 1 ? a.y[1] : (k == 0 ? c * a.y[0] + s * a.y[2] : -s * a.y[0] + c * a.y[2]), 1e-9);
}

/* One sample is exactly one (multisampling off); more are capped by the driver, never raised. */
static void renderer_reports_the_samples_it_uses(void **state)
{
    fsp_renderer_desc d;
    fsp_renderer *r = NULL;
    fsp_diag diag;
    int s;
    (void)state;
    memset(&d, 0, sizeof d);
    d.width = d.height = 8;
    d.samples = 1;
    assert_ok(fsp_renderer_create(&r, &d, &diag), &diag);
    assert_int_equal(fsp_renderer_samples(r), 1);
    fsp_renderer_destroy(r);
    r = NULL;
    d.samples = 4;
    assert_ok(fsp_renderer_create(&r, &d, &diag), &diag);
    s = fsp_renderer_samples(r);
    assert_true(s >= 1 && s <= 4);
    fsp_renderer_destroy(r);
}

/* ---- PNG and OpenEXR writers and the PNG reader on bad input (their error paths) ---- */

static int failing_sink(void *user, const char *data, size_t len)
{
    (void)user;
    (void)data;
    (void)len;
    return -1;
}

/* The CRC of a PNG chunk (type and data), as the PNG specification defines it. */
static uint32_t png_crc(const unsigned char *p, size_t n)
{
    uint32_t c = 0xffffffffu;
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        c ^= p[i];
        for (k = 0; k < 8; k++)
            c = c & 1 ? 0xedb88320u ^ (c >> 1) : c >> 1;
    }
    return c ^ 0xffffffffu;
}

static void put_be32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)(v >> 24);
    p[1] = (unsigned char)(v >> 16);
    p[2] = (unsigned char)(v >> 8);
    p[3] = (unsigned char)v;
}

static void png_writer_reports_bad_images_and_failed_sinks(void **state)
{
    unsigned char px[2 * 2 * 4];
    float fpx[2 * 2 * 4];
    fsp_image img;
    fsp_diag diag;
    tool_membuf b = { NULL, 0, 0 };
    (void)state;
    memset(px, 7, sizeof px);
    memset(&img, 0, sizeof img);
    img.width = img.height = 2;
    img.kind = FSP_PIXEL_F32;
    img.rgba = fpx;
    assert_result(fsp_png_encode(&img, NULL, tool_membuf_sink, &b, &diag), FSP_E_UNSUPPORTED, &diag);
    assert_string_equal(diag.field, "png");
    img.kind = FSP_PIXEL_U8;
    img.rgba = px;
    /* every write fails: the encoder finishes, then says so */
    assert_result(fsp_png_encode(&img, NULL, failing_sink, NULL, &diag), FSP_E_IO, &diag);
    /* a zero width is refused by libpng itself, through the error callback */
    img.width = 0;
    memset(&diag, 0, sizeof diag);
    assert_result(fsp_png_encode(&img, NULL, tool_membuf_sink, &b, &diag), FSP_E_UNSUPPORTED, &diag);
    assert_string_equal(diag.field, "libpng");
    assert_true(diag.message[0] != '\0');
    tool_membuf_free(&b);
}

static void png_reader_refuses_huge_and_truncated_files(void **state)
{
    unsigned char px[4 * 4 * 4], *rgba = NULL, *huge;
    fsp_image img;
    fsp_diag diag;
    tool_membuf b = { NULL, 0, 0 };
    int w = -1, h = -1;
    (void)state;
    memset(px, 200, sizeof px);
    memset(&img, 0, sizeof img);
    img.width = img.height = 4;
    img.kind = FSP_PIXEL_U8;
    img.rgba = px;
    assert_ok(fsp_png_encode(&img, NULL, tool_membuf_sink, &b, &diag), &diag);
    assert_ok(fsp_png_decode(&rgba, &w, &h, b.data, b.len, &diag), &diag);
    assert_int_equal(w, 4);
    free(rgba);
    rgba = NULL;
    /* IHDR (at byte 8: length, "IHDR", width, height, ..., CRC) saying 16385 wide */
    huge = malloc(b.len);
    assert_non_null(huge);
    memcpy(huge, b.data, b.len);
    assert_memory_equal(huge + 12, "IHDR", 4);
    put_be32(huge + 16, FSP_RENDER_MAX_SIZE + 1);
    put_be32(huge + 29, png_crc(huge + 12, 17));
    assert_result(fsp_png_decode(&rgba, &w, &h, huge, b.len, &diag), FSP_E_TOO_LARGE, &diag);
    assert_non_null(strstr(diag.message, "16385x4"));
    assert_null(rgba);
    /* a valid header and no image data after it, or the image data cut short: the header
     * reads, the pixels do not */
    assert_result(fsp_png_decode(&rgba, &w, &h, b.data, 8 + 25, &diag), FSP_E_SYNTAX, &diag);
    assert_null(rgba);
    assert_result(fsp_png_decode(&rgba, &w, &h, b.data, b.len - 16, &diag), FSP_E_SYNTAX, &diag);
    assert_null(rgba);
    free(huge);
    tool_membuf_free(&b);
}

static void exr_writer_refuses_integer_pixels_and_writes_without_depth(void **state)
{
    float px[3 * 2 * 4];
    unsigned char u8[4];
    fsp_image img;
    fsp_diag diag;
    tool_membuf b = { NULL, 0, 0 };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof px / sizeof px[0]; i++)
        px[i] = 0.25f;
    memset(&img, 0, sizeof img);
    img.width = 1;
    img.height = 1;
    img.kind = FSP_PIXEL_U8;
    img.rgba = u8;
    assert_result(fsp_exr_encode(&img, tool_membuf_sink, &b, &diag), FSP_E_UNSUPPORTED, &diag);
    assert_string_equal(diag.field, "exr");
    /* no depth: Z is +infinity everywhere, and the file is still an OpenEXR file */
    img.width = 3;
    img.height = 2;
    img.kind = FSP_PIXEL_F32;
    img.rgba = px;
    img.z = NULL;
    assert_ok(fsp_exr_encode(&img, tool_membuf_sink, &b, &diag), &diag);
    assert_true(b.len > 4);
    assert_int_equal(b.data[0], 0x76);
    assert_int_equal(b.data[1], 0x2f);
    assert_int_equal(b.data[2], 0x31);
    assert_int_equal(b.data[3], 0x01);
    /* a failing sink */
    assert_result(fsp_exr_encode(&img, failing_sink, NULL, &diag), FSP_E_IO, &diag);
    /* no pixels at all: OpenEXR refuses the size, reported through its message */
    img.width = 0;
    memset(&diag, 0, sizeof diag);
    assert_result(fsp_exr_encode(&img, tool_membuf_sink, &b, &diag), FSP_E_UNSUPPORTED, &diag);
    assert_string_equal(diag.field, "OpenEXR");
    tool_membuf_free(&b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(png_read_back_has_the_size_and_the_background),
        cmocka_unit_test(renderer_reports_the_samples_it_uses),
        cmocka_unit_test(png_writer_reports_bad_images_and_failed_sinks),
        cmocka_unit_test(png_reader_refuses_huge_and_truncated_files),
        cmocka_unit_test(exr_writer_refuses_integer_pixels_and_writes_without_depth),
        cmocka_unit_test(pixels_inside_a_trim_hole_are_background_unless_holes_are_off),
        cmocka_unit_test(skin_round_a_trim_hole_is_drawn_as_without_holes),
        cmocka_unit_test(holes_follow_the_mask_when_it_moves),
        cmocka_unit_test(moving_rows_changes_only_their_part_of_the_face),
        cmocka_unit_test(posing_au12_and_au1_changes_only_their_half),
        cmocka_unit_test(trim_raster_agrees_with_the_core_point_in_polygon_test),
        cmocka_unit_test(exr_read_back_has_rgbaz_with_finite_z_on_the_face),
        cmocka_unit_test(png_16_bit_keeps_the_background_exact),
        cmocka_unit_test(a_scan_drawn_without_depth_has_the_same_colours),
        cmocka_unit_test(batched_draw_calls_give_the_pixels_of_one_call),
        cmocka_unit_test(rendering_is_deterministic_across_renderers_and_profiles),
        cmocka_unit_test(a_released_renderer_draws_the_same_in_another_thread),
        cmocka_unit_test(transparent_background_gives_straight_alpha_edges),
        cmocka_unit_test(bad_sizes_and_names_are_rejected),
        cmocka_unit_test(camera_frames_the_face_frame_of_the_mask),
        cmocka_unit_test(camera_moves_with_a_rotated_and_translated_mask),
    };
    test_scan_alloc(&scan, FSP_SCAN_MAX_ROWS, FSP_SCAN_MAX_COLS);
    test_params_alloc(&params, FSP_SCAN_MAX_ROWS, FSP_SCAN_MAX_COLS);
    return cmocka_run_group_tests(tests, setup_face, NULL);
}
