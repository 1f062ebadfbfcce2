/* tools/common/files.c — the formats from and to files. */
#include <stdlib.h>

#include "files.h"
#include "tool.h"

typedef fsp_result (*reader_fn)(void *obj, const char *buf, size_t len, fsp_diag *diag);

static int load(void *obj, const char *path, reader_fn read)
{
    size_t len;
    char *buf = tool_read_file(path, &len);
    fsp_diag diag = { 0, 0, "", "" };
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

static fsp_result read_scan(void *o, const char *b, size_t n, fsp_diag *d)
{
    return fsp_scan_read(o, b, n, d);
}
static fsp_result read_mask(void *o, const char *b, size_t n, fsp_diag *d)
{
    return fsp_mask_read(o, b, n, d);
}
static fsp_result read_landmarks(void *o, const char *b, size_t n, fsp_diag *d)
{
    return fsp_landmarks_read(o, b, n, d);
}

int tool_load_scan(fsp_scan *scan, const char *path)
{
    return load(scan, path, read_scan);
}
int tool_load_mask(fsp_mask *mask, const char *path)
{
    return load(mask, path, read_mask);
}
int tool_load_landmarks(fsp_landmarks *lm, const char *path)
{
    return load(lm, path, read_landmarks);
}

int tool_save(const char *path, tool_writer_fn write, const void *obj)
{
    tool_out o;
    fsp_result r;
    if (tool_out_open(&o, path) != 0)
        return -1;
    r = write(obj, tool_out_sink, &o);
    if (r != FSP_OK) {
        if (r == FSP_E_IO)
            tool_error("%s: write failed: %s", path, tool_out_error(&o));
        else
            tool_error("%s: %s", path, fsp_result_string(r));
        tool_out_abort(&o);
        return -1;
    }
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

int tool_save_scan(const fsp_scan *scan, const char *path)
{
    return tool_save(path, write_scan, scan);
}
int tool_save_mask(const fsp_mask *mask, const char *path)
{
    return tool_save(path, write_mask, mask);
}
int tool_save_landmarks(const fsp_landmarks *lm, const char *path)
{
    return tool_save(path, write_landmarks, lm);
}
