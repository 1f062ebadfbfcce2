/* tools/common/files.c — the formats from and to files. */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "files.h"
#include "tool.h"

typedef fsp_result (*reader_fn)(void *obj, const char *buf, size_t len, fsp_diag *diag);

static int load(void *obj, const char *path, reader_fn read, size_t max)
{
    size_t len;
    char *buf = tool_read_file_max(path, &len, max);
    fsp_diag diag = { 0, 0, -1, "", "" };
    fsp_result r;
    if (!buf)
        return -1;
    r = read(obj, buf, len, &diag);
    free(buf);
    if (r != FSP_OK) {
        tool_report(path, r, &diag);
        return -1;
    }
    return 0;
}

static fsp_result read_mask(void *o, const char *b, size_t n, fsp_diag *d)
{
    return fsp_mask_read(o, b, n, d);
}
/* The mask's values within a 32-bit float's range (tool_load_mask_float). */
static fsp_result read_mask_float(void *o, const char *b, size_t n, fsp_diag *d)
{
    return fsp_mask_read_within(o, b, n, FLT_MAX, d);
}
static fsp_result read_landmarks(void *o, const char *b, size_t n, fsp_diag *d)
{
    return fsp_landmarks_read(o, b, n, d);
}

/* The struct first, then its memory, rounded up so the memory starts 16-byte aligned. */
#define HEAD_BYTES(t) ((sizeof(t) + 15) / 16 * 16)

fsp_scan *tool_scan_new(int rows, int cols)
{
    size_t bytes = fsp_scan_bytes(rows, cols);
    fsp_scan *scan;
    if (bytes == 0) {
        tool_error("a %d x %d grid is outside 1..%d x 1..%d", rows, cols, FSP_SCAN_MAX_ROWS,
                   FSP_SCAN_MAX_COLS);
        return NULL;
    }
    scan = malloc(HEAD_BYTES(fsp_scan) + bytes);
    if (!scan) {
        tool_error("out of memory for a %d x %d grid", rows, cols);
        return NULL;
    }
    fsp_scan_init(scan, rows, cols, (char *)scan + HEAD_BYTES(fsp_scan), bytes);
    return scan;
}

fsp_params *tool_params_new(int rows, int cols)
{
    size_t bytes = fsp_params_bytes(rows, cols);
    fsp_params *p;
    if (bytes == 0) {
        tool_error("a %d x %d grid is outside 1..%d x 1..%d", rows, cols, FSP_SCAN_MAX_ROWS,
                   FSP_SCAN_MAX_COLS);
        return NULL;
    }
    p = malloc(HEAD_BYTES(fsp_params) + bytes);
    if (!p) {
        tool_error("out of memory for the parameters of a %d x %d grid", rows, cols);
        return NULL;
    }
    fsp_params_init(p, rows, cols, (char *)p + HEAD_BYTES(fsp_params), bytes);
    return p;
}

fsp_scan *tool_load_scan(const char *path)
{
    size_t len;
    char *buf = tool_read_file(path, &len);
    fsp_diag diag = { 0, 0, -1, "", "" };
    fsp_result r;
    fsp_scan *scan = NULL;
    int rows, cols;
    if (!buf)
        return NULL;
    r = fsp_scan_read_size(&rows, &cols, buf, len, &diag);
    if (r == FSP_OK) {
        scan = tool_scan_new(rows, cols);
        if (!scan) {
            free(buf);
            return NULL;
        }
        r = fsp_scan_read(scan, buf, len, &diag);
    }
    free(buf);
    if (r != FSP_OK) {
        tool_report(path, r, &diag);
        free(scan);
        return NULL;
    }
    return scan;
}
int tool_load_mask(fsp_mask *mask, const char *path)
{
    return load(mask, path, read_mask, TOOL_MAX_SMALL_FILE);
}
int tool_load_mask_float(fsp_mask *mask, const char *path)
{
    return load(mask, path, read_mask_float, TOOL_MAX_SMALL_FILE);
}
int tool_load_landmarks(fsp_landmarks *lm, const char *path)
{
    return load(lm, path, read_landmarks, TOOL_MAX_SMALL_FILE);
}

static fsp_result read_template(void *o, const char *b, size_t n, fsp_diag *d)
{
    return fsp_template_read(o, b, n, d);
}
int tool_load_template(fsp_template *t, const char *path)
{
    return load(t, path, read_template, TOOL_MAX_SMALL_FILE);
}

int tool_save_begin(tool_out *o, const char *path, tool_writer_fn write, const void *obj)
{
    fsp_result r;
    if (tool_out_open(o, path) != 0)
        return -1;
    r = write(obj, tool_out_sink, o);
    if (r != FSP_OK) {
        if (r == FSP_E_IO)
            tool_error("%s: write failed: %s", path, tool_out_error(o));
        else
            tool_error("%s: %s", path, fsp_result_string(r));
        tool_out_abort(o);
        return -1;
    }
    return 0;
}

int tool_save(const char *path, tool_writer_fn write, const void *obj)
{
    tool_out o;
    if (tool_save_begin(&o, path, write, obj) != 0)
        return -1;
    return tool_out_commit(&o);
}

static fsp_result write_scan(const void *o, fsp_sink_fn s, void *u)
{
    return fsp_scan_write(o, s, u);
}
static fsp_result write_mask(const void *o, fsp_sink_fn s, void *u)
{
    return fsp_mask_write(o, s, u);
}
static fsp_result write_landmarks(const void *o, fsp_sink_fn s, void *u)
{
    return fsp_landmarks_write(o, s, u);
}

/* Readers refuse inf and nan, so writers never write them: each check names the first
 * value that is not finite. */
int tool_check_scan_finite(const fsp_scan *scan, const char *path)
{
    static const char axis[] = "xyz";
    static const char *const cyl[4] = { "y0", "dy", "theta0", "dtheta" };
    int i, k, n = scan->rows * scan->cols;
    for (k = 0; k < 4 && scan->has_cylinder; k++)
        if (!isfinite(scan->cylinder[k])) {
            tool_error("%s: cylinder %s = %g is not finite; nothing written", path, cyl[k],
                       scan->cylinder[k]);
            return -1;
        }
    for (i = 0; i < n; i++) {
        if (!scan->valid[i])
            continue;
        for (k = 0; k < 3; k++)
            if (!isfinite(scan->xyz[i][k])) {
                tool_error("%s: sample row %d col %d: %c = %g is not finite; nothing written",
                           path, i / scan->cols, i % scan->cols, axis[k], scan->xyz[i][k]);
                return -1;
            }
    }
    return 0;
}

int tool_check_mask_finite(const fsp_mask *mask, const char *path)
{
    static const char *const name[FSP_MASK_DIM] = { "x", "y", "z", "s", "t" };
    int r, c, k;
    for (r = 0; r < FSP_MASK_ROWS; r++)
        for (c = 0; c < FSP_MASK_COLS; c++)
            for (k = 0; k < FSP_MASK_DIM; k++)
                if (!isfinite(mask->cp[r][c][k])) {
                    tool_error("%s: control point %d %d: %s = %g is not finite; nothing written",
                               path, r, c, k < 5 ? name[k] : "?", mask->cp[r][c][k]);
                    return -1;
                }
    return 0;
}

int tool_save_scan(const fsp_scan *scan, const char *path)
{
    if (tool_check_scan_finite(scan, path))
        return -1;
    return tool_save(path, write_scan, scan);
}
int tool_save_mask(const fsp_mask *mask, const char *path)
{
    if (tool_check_mask_finite(mask, path))
        return -1;
    return tool_save(path, write_mask, mask);
}
int tool_texture_from(char *out, size_t cap, const char *name, const char *from, const char *to)
{
    char src[8192], abs[8192], dir[8192], absdir[8192], rel[8192];
    const char *slash;
    if (name[0] == '/') {
        if (strlen(name) >= cap) {
            tool_error("%s: the texture's path %s is longer than %d bytes", to, name, (int)cap - 1);
            return -1;
        }
        strcpy(out, name);
        return 0;
    }
    slash = from ? strrchr(from, '/') : NULL;
    snprintf(src, sizeof src, "%.*s%s", slash ? (int)(slash - from + 1) : 0, from ? from : "",
             name);
    slash = strrchr(to, '/');
    if (!slash)
        snprintf(dir, sizeof dir, ".");
    else
        snprintf(dir, sizeof dir, "%.*s", slash == to ? 1 : (int)(slash - to), to);
    if (tool_resolve_name(src, abs, sizeof abs) != 0 ||
        tool_resolve_name(dir, absdir, sizeof absdir) != 0) {
        tool_error("%s: the texture %s cannot be located (its folder does not exist)",
                   from ? from : to, src);
        return -1;
    }
    tool_relative_path(abs, absdir, rel, sizeof rel);
    if (strlen(rel) >= cap) {
        tool_error("%s: the texture's path from here, %s, is longer than %d bytes", to, rel,
                   (int)cap - 1);
        return -1;
    }
    strcpy(out, rel);
    return 0;
}

int tool_save_mask_from(const fsp_mask *mask, const char *path, const char *from)
{
    static fsp_mask moved;
    moved = *mask;
    if (mask->texture[0] &&
        tool_texture_from(moved.texture, sizeof moved.texture, mask->texture, from, path) != 0)
        return -1;
    return tool_save_mask(&moved, path);
}

int tool_save_landmarks(const fsp_landmarks *lm, const char *path)
{
    return tool_save(path, write_landmarks, lm);
}

/* The synthetic face fitted into *base and, with `refine`, refined into *refined. */
static int synth_fit(fsp_mask *base, fsp_mask *refined, const fsp_refine_desc *refine)
{
    fsp_scan *scan = tool_scan_new(200, 200);
    fsp_params *params = tool_params_new(200, 200);
    fsp_landmarks lm;
    fsp_fit_desc fd;
    size_t ws, rs = 0;
    void *work = NULL;
    fsp_result r = FSP_E_BUFFER;
    if (!scan || !params || fsp_synth_face(scan, &lm, NULL) != FSP_OK ||
        fsp_param_pinned(params, scan, &lm, NULL) != FSP_OK)
        goto done;
    ws = fsp_fit_workspace_size(scan);
    if (refine)
        rs = fsp_refine_workspace_size(scan, refine);
    work = malloc(ws > rs ? ws : rs);
    if (!work)
        goto done;
    memset(&fd, 0, sizeof fd);
    fd.skip_errors = 1;
    fsp_mask_init(base);
    fsp_mask_default_trims(base);
    r = fsp_fit_grid(base, scan, params, &fd, work, ws, NULL, NULL);
    if (r == FSP_OK && refine) {
        *refined = *base;
        r = fsp_refine_fit(refined, scan, params, refine, work, rs, NULL, NULL);
    }
done:
    free(work);
    free(params);
    free(scan);
    if (r != FSP_OK)
        tool_error("the synthetic face did not fit: %s", fsp_result_string(r));
    return r == FSP_OK ? 0 : -1;
}

int tool_synth_mask(fsp_mask *mask)
{
    return synth_fit(mask, NULL, NULL);
}

int tool_synth_mask_refined(fsp_mask *mask, fsp_mask *refined, const fsp_refine_desc *refine)
{
    static fsp_mask scratch;
    return synth_fit(mask ? mask : &scratch, refined, refine);
}
