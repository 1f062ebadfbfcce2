/* tools/common/tool.c — files, diagnostics, timing and progress for the tools. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "tool.h"

const char *tool_name = "facespline";

/* Larger inputs than this are refused: no format of ours needs more. */
#define TOOL_MAX_FILE (1024L * 1024L * 1024L)

void tool_error(const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "%s: ", tool_name);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

char *tool_read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    char *buf = NULL;
    size_t cap = 0, n = 0;
    if (!f) {
        tool_error("%s: %s", path, strerror(errno));
        return NULL;
    }
    for (;;) {
        size_t got;
        if (n + 65536 + 1 > cap) {
            char *nb;
            cap = cap ? cap * 2 : 1 << 20;
            if (cap > (size_t)TOOL_MAX_FILE + 1) {
                tool_error("%s: file larger than %ld bytes", path, TOOL_MAX_FILE);
                goto fail;
            }
            nb = realloc(buf, cap);
            if (!nb) {
                tool_error("%s: out of memory", path);
                goto fail;
            }
            buf = nb;
        }
        got = fread(buf + n, 1, cap - n - 1, f);
        n += got;
        if (got == 0) {
            if (ferror(f)) {
                tool_error("%s: %s", path, strerror(errno));
                goto fail;
            }
            break;
        }
    }
    fclose(f);
    buf[n] = '\0';
    *len = n;
    return buf;
fail:
    fclose(f);
    free(buf);
    return NULL;
}

void tool_report(const char *path, fsp_result r, const fsp_diag *diag)
{
    if (diag && diag->line > 0 && diag->field[0])
        fprintf(stderr, "%s: %s:%d: %s: %s (%s)\n", tool_name, path, diag->line, diag->field,
                diag->message, fsp_result_string(r));
    else if (diag && diag->line > 0)
        fprintf(stderr, "%s: %s:%d: %s (%s)\n", tool_name, path, diag->line, diag->message,
                fsp_result_string(r));
    else if (diag && diag->message[0])
        fprintf(stderr, "%s: %s: %s%s%s (%s)\n", tool_name, path, diag->field,
                diag->field[0] ? ": " : "", diag->message, fsp_result_string(r));
    else
        fprintf(stderr, "%s: %s: %s\n", tool_name, path, fsp_result_string(r));
}

int tool_out_open(tool_out *o, const char *path)
{
    const char *slash;
    size_t dirlen;
    int fd;
    memset(o, 0, sizeof *o);
    if (strlen(path) + 16 >= sizeof o->tmp) {
        tool_error("%s: path too long", path);
        return -1;
    }
    strcpy(o->path, path);
    slash = strrchr(path, '/');
    dirlen = slash ? (size_t)(slash - path + 1) : 0;
    memcpy(o->tmp, path, dirlen);
    snprintf(o->tmp + dirlen, sizeof o->tmp - dirlen, ".%s.XXXXXX", path + dirlen);
    fd = mkstemp(o->tmp);
    if (fd < 0) {
        tool_error("%s: cannot create a temporary file beside it: %s", path, strerror(errno));
        o->tmp[0] = '\0';
        return -1;
    }
    o->f = fdopen(fd, "wb");
    if (!o->f) {
        close(fd);
        unlink(o->tmp);
        tool_error("%s: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}

int tool_out_commit(tool_out *o)
{
    int bad = ferror(o->f);
    mode_t m;
    if (fclose(o->f) != 0)
        bad = 1;
    o->f = NULL;
    if (bad) {
        tool_error("%s: write failed: %s", o->path, strerror(errno));
        unlink(o->tmp);
        return -1;
    }
    /* mkstemp makes the file 0600; outputs are ordinary files. */
    m = umask(0);
    umask(m);
    chmod(o->tmp, 0666 & ~m);
    if (rename(o->tmp, o->path) != 0) {
        tool_error("%s: %s", o->path, strerror(errno));
        unlink(o->tmp);
        return -1;
    }
    return 0;
}

void tool_out_abort(tool_out *o)
{
    if (o->f)
        fclose(o->f);
    o->f = NULL;
    if (o->tmp[0])
        unlink(o->tmp);
}

int tool_out_sink(void *user, const char *data, size_t len)
{
    tool_out *o = user;
    return fwrite(data, 1, len, o->f) == len ? 0 : -1;
}

double tool_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void tool_progress_begin(tool_progress *p, int total, int quiet)
{
    p->enabled = !quiet && isatty(2);
    p->total = total;
    p->start = tool_now();
}

void tool_progress_step(tool_progress *p, int done, const char *what)
{
    int width = 30, filled, i;
    double el, eta;
    if (!p->enabled || p->total <= 0)
        return;
    filled = (int)((long)width * done / p->total);
    el = tool_now() - p->start;
    eta = done > 0 ? el * (p->total - done) / done : 0.0;
    fprintf(stderr, "\r%s [", what);
    for (i = 0; i < width; i++)
        fputc(i < filled ? '#' : '.', stderr);
    fprintf(stderr, "] %d/%d  %.1fs, %.1fs left ", done, p->total, el, eta);
    fflush(stderr);
}

void tool_progress_end(tool_progress *p)
{
    if (p->enabled)
        fputc('\n', stderr);
}

int tool_parse_int(const char *s, long lo, long hi, long *out)
{
    char *e;
    long v;
    errno = 0;
    v = strtol(s, &e, 10);
    if (!*s || *e || errno || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

int tool_parse_real(const char *s, double *out)
{
    char *e;
    double v;
    errno = 0;
    v = strtod(s, &e);
    if (!*s || *e || errno || !isfinite(v))
        return -1;
    *out = v;
    return 0;
}
