/* tools/common/tool.c — files, diagnostics, timing and progress for the tools. */
#define _XOPEN_SOURCE 700 /* realpath */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "tool.h"

const char *tool_name = "facespline";

/* The inputs this run has opened, by identity, so that no output replaces one of them. */
#define TOOL_MAX_INPUTS 64
static struct {
    dev_t dev;
    ino_t ino;
    char path[256];
} inputs[TOOL_MAX_INPUTS];
static int ninputs;

static void note_input(const struct stat *st, const char *path)
{
    int k;
    for (k = 0; k < ninputs; k++)
        if (inputs[k].dev == st->st_dev && inputs[k].ino == st->st_ino)
            return;
    if (ninputs == TOOL_MAX_INPUTS)
        return;
    inputs[ninputs].dev = st->st_dev;
    inputs[ninputs].ino = st->st_ino;
    snprintf(inputs[ninputs].path, sizeof inputs[ninputs].path, "%s", path);
    ninputs++;
}

void tool_error(const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "%s: ", tool_name);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

char *tool_read_file_max(const char *path, size_t *len, size_t max)
{
    FILE *f = fopen(path, "rb");
    char *buf = NULL;
    size_t cap = 0, n = 0;
    struct stat st;
    if (!f) {
        tool_error("%s: %s", path, strerror(errno));
        return NULL;
    }
    if (fstat(fileno(f), &st) != 0) {
        tool_error("%s: %s", path, strerror(errno));
        fclose(f);
        return NULL;
    }
    if (S_ISDIR(st.st_mode)) {
        tool_error("%s: is a directory", path);
        fclose(f);
        return NULL;
    }
    note_input(&st, path);
    /* A regular file's size is known before reading: refuse it at once, and read it into
     * one buffer of that size (plus one byte, to notice a file that grew). Anything else
     * (a pipe, a device) is read in growing chunks up to the same limit. */
    if (S_ISREG(st.st_mode)) {
        if ((unsigned long long)st.st_size > (unsigned long long)max) {
            tool_error("%s: %lld bytes, larger than the limit of %zu bytes for this input", path,
                       (long long)st.st_size, max);
            fclose(f);
            return NULL;
        }
        cap = (size_t)st.st_size + 2;
    } else {
        cap = max < 65536 ? max + 2 : 65536;
    }
    for (;;) {
        size_t got;
        if (n + 1 >= cap) {
            char *nb;
            size_t ncap = cap * 2;
            if (ncap > max + 2)
                ncap = max + 2;
            if (ncap <= cap) {
                tool_error("%s: larger than the limit of %zu bytes for this input", path, max);
                goto fail;
            }
            nb = realloc(buf, ncap);
            if (!nb) {
                tool_error("%s: out of memory", path);
                goto fail;
            }
            buf = nb;
            cap = ncap;
        }
        if (!buf) {
            buf = malloc(cap);
            if (!buf) {
                tool_error("%s: out of memory", path);
                goto fail;
            }
        }
        got = fread(buf + n, 1, cap - n - 1, f);
        n += got;
        if (n > max) {
            tool_error("%s: larger than the limit of %zu bytes for this input", path, max);
            goto fail;
        }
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

char *tool_read_file(const char *path, size_t *len)
{
    return tool_read_file_max(path, len, TOOL_MAX_FILE);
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

/* The file a write to path lands on: path itself, or the end of its chain of symbolic links
 * (a relative link is relative to the link's folder). Returns -1 for a loop. */
static int resolve_links(const char *path, char *out, size_t cap)
{
    char cur[4096], link[4096];
    int hops;
    if (strlen(path) >= sizeof cur)
        return -1;
    strcpy(cur, path);
    for (hops = 0; hops < 32; hops++) {
        struct stat st;
        ssize_t n;
        if (lstat(cur, &st) != 0 || !S_ISLNK(st.st_mode)) {
            if (strlen(cur) >= cap)
                return -1;
            strcpy(out, cur);
            return 0;
        }
        n = readlink(cur, link, sizeof link - 1);
        if (n < 0)
            return -1;
        link[n] = '\0';
        if (link[0] == '/') {
            strcpy(cur, link);
        } else {
            char *slash = strrchr(cur, '/');
            size_t dirlen = slash ? (size_t)(slash - cur + 1) : 0;
            if (dirlen + (size_t)n >= sizeof cur)
                return -1;
            memcpy(cur + dirlen, link, (size_t)n + 1);
        }
    }
    return -1;
}

/* A name for a file that may not exist yet: its folder resolved, then its base name. */
static int canonical_name(const char *path, char *out, size_t cap)
{
    char dir[4096], rdir[PATH_MAX];
    const char *slash = strrchr(path, '/'), *base = slash ? slash + 1 : path;
    if (!slash)
        strcpy(dir, ".");
    else if (slash == path)
        strcpy(dir, "/");
    else if ((size_t)(slash - path) < sizeof dir)
        snprintf(dir, sizeof dir, "%.*s", (int)(slash - path), path);
    else
        return -1;
    if (!realpath(dir, rdir))
        return -1;
    return snprintf(out, cap, "%s/%s", rdir, base) < (int)cap ? 0 : -1;
}

/* `target` (absolute, normalised) relative to the folder `from` (absolute, normalised). */
void tool_relative_path(const char *target, const char *from, char *out, size_t cap)
{
    size_t common = 0, i, n = 0;
    const char *rest;
    for (i = 0; target[i] && from[i] && target[i] == from[i]; i++)
        if (target[i] == '/')
            common = i;
    if (from[i] == '\0' && target[i] == '/')
        common = i;
    else if (from[i] == '\0' && i == 1) /* from is "/" */
        common = 0;
    out[0] = '\0';
    for (i = common; from[i]; i++)
        if (from[i] == '/' && from[i + 1])
            n += (size_t)snprintf(out + n, n < cap ? cap - n : 0, "../");
    rest = target + common + 1;
    snprintf(out + (n < cap ? n : cap - 1), n < cap ? cap - n : 1, "%s", rest);
}

int tool_resolve_name(const char *path, char *out, size_t cap)
{
    char r[PATH_MAX];
    if (realpath(path, r))
        return snprintf(out, cap, "%s", r) < (int)cap ? 0 : -1;
    return canonical_name(path, out, cap);
}

int tool_same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    int ea = stat(a, &sa) == 0, eb = stat(b, &sb) == 0;
    char la[4096], lb[4096], ra[4096 + PATH_MAX], rb[4096 + PATH_MAX];
    if (ea && eb)
        return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
    if (ea || eb)
        return 0;
    if (resolve_links(a, la, sizeof la) || resolve_links(b, lb, sizeof lb))
        return !strcmp(a, b);
    /* canonical_name may not write over its input: its base name points into it. */
    if (canonical_name(la, ra, sizeof ra) || canonical_name(lb, rb, sizeof rb))
        return !strcmp(a, b);
    return !strcmp(ra, rb);
}

int tool_check_files(const char *const *outs, int nout, const char *const *ins, int nin)
{
    int i, k;
    for (i = 0; i < nout; i++) {
        if (!outs[i])
            continue;
        for (k = 0; k < nin; k++)
            if (ins[k] && tool_same_file(outs[i], ins[k])) {
                tool_error("%s: the output is the input %s; refusing to overwrite it", outs[i],
                           ins[k]);
                return -1;
            }
        for (k = 0; k < i; k++)
            if (outs[k] && tool_same_file(outs[i], outs[k])) {
                tool_error("%s: two outputs are the same file (%s); give each its own name",
                           outs[i], outs[k]);
                return -1;
            }
    }
    return 0;
}

int tool_out_open(tool_out *o, const char *path)
{
    const char *slash;
    size_t dirlen;
    int fd, k;
    struct stat st;
    memset(o, 0, sizeof *o);
    if (strlen(path) + 16 >= sizeof o->tmp) {
        tool_error("%s: path too long", path);
        return -1;
    }
    strcpy(o->path, path);
    /* Write through a symbolic link: the new file replaces the link's target. */
    if (resolve_links(path, o->target, sizeof o->target - 16) != 0) {
        tool_error("%s: too many levels of symbolic links, or a link too long", path);
        return -1;
    }
    o->mode = -1;
    if (stat(o->target, &st) == 0) {
        if (!S_ISREG(st.st_mode)) {
            tool_error("%s: exists and is not a regular file; refusing to replace it", path);
            return -1;
        }
        for (k = 0; k < ninputs; k++)
            if (inputs[k].dev == st.st_dev && inputs[k].ino == st.st_ino) {
                tool_error("%s: the output is the input %s; refusing to overwrite it", path,
                           inputs[k].path);
                return -1;
            }
        o->mode = (int)(st.st_mode & 07777);
    }
    slash = strrchr(o->target, '/');
    dirlen = slash ? (size_t)(slash - o->target + 1) : 0;
    memcpy(o->tmp, o->target, dirlen);
    snprintf(o->tmp + dirlen, sizeof o->tmp - dirlen, ".%s.XXXXXX", o->target + dirlen);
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

int tool_out_close(tool_out *o)
{
    int bad = ferror(o->f), err = o->err;
    if (fflush(o->f) != 0) {
        bad = 1;
        err = errno;
    }
    if (fclose(o->f) != 0 && !bad) {
        bad = 1;
        err = errno;
    }
    o->f = NULL;
    if (bad) {
        tool_error("%s: write failed: %s", o->path, strerror(err ? err : EIO));
        unlink(o->tmp);
        o->tmp[0] = '\0';
        return -1;
    }
    return 0;
}

int tool_out_commit(tool_out *o)
{
    mode_t m;
    if (o->f && tool_out_close(o) != 0)
        return -1;
    /* mkstemp makes the file 0600: an output that replaces a file keeps that file's mode,
     * a new one is an ordinary file (0666 less the umask). */
    if (o->mode >= 0) {
        chmod(o->tmp, (mode_t)o->mode);
    } else {
        m = umask(0);
        umask(m);
        chmod(o->tmp, 0666 & ~m);
    }
    if (rename(o->tmp, o->target) != 0) {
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
    if (fwrite(data, 1, len, o->f) == len)
        return 0;
    o->err = errno;
    return -1;
}

const char *tool_out_error(const tool_out *o)
{
    return strerror(o->err ? o->err : EIO);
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
    p->enabled = 0;
}

void tool_progress_clear(tool_progress *p)
{
    if (p && p->enabled) {
        fputs("\r\033[K", stderr);
        fflush(stderr);
    }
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

int tool_membuf_sink(void *user, const char *data, size_t len)
{
    tool_membuf *m = user;
    if (len >= (size_t)-1 - m->len)
        return -1;
    if (m->len + len + 1 > m->cap) {
        size_t cap = m->cap ? m->cap : 4096;
        char *nd;
        while (cap < m->len + len + 1)
            cap = cap > (size_t)-1 / 2 ? m->len + len + 1 : 2 * cap;
        nd = realloc(m->data, cap);
        if (!nd)
            return -1;
        m->data = nd;
        m->cap = cap;
    }
    if (len)
        memcpy(m->data + m->len, data, len);
    m->len += len;
    m->data[m->len] = '\0';
    return 0;
}

void tool_membuf_free(tool_membuf *m)
{
    free(m->data);
    m->data = NULL;
    m->len = m->cap = 0;
}

int tool_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

double tool_median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, tool_cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
