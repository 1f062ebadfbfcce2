/* tools/common/tool.c — files, diagnostics, timing and progress for the tools. */
#define _XOPEN_SOURCE 700 /* realpath */
#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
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

/* Copies s into out (cap bytes, NUL-terminated), each byte that could act on a terminal as
 * a \xNN escape: C0 controls, DEL, the C1 controls (U+0080..U+009F) and bytes that are
 * not part of well-formed UTF-8. Printable ASCII and well-formed UTF-8 pass unchanged. */
static void escape_into(char *out, size_t cap, const char *s)
{
    static const char hex[] = "0123456789abcdef";
    const unsigned char *p = (const unsigned char *)s;
    size_t n = 0;
    if (cap == 0)
        return;
    while (*p) {
        unsigned c = *p;
        int len = 0, k;
        unsigned long cp = 0;
        if (c >= 0x20 && c < 0x7f) {
            len = 1;
        } else if (c >= 0xc2 && c <= 0xf4) {
            len = c < 0xe0 ? 2 : c < 0xf0 ? 3 : 4;
            cp = c & (0x3fu >> (len - 1));
            for (k = 1; k < len; k++) {
                if ((p[k] & 0xc0) != 0x80) {
                    len = 0;
                    break;
                }
                cp = cp << 6 | (p[k] & 0x3fu);
            }
            /* overlong forms, surrogates, beyond U+10FFFF and the C1 controls */
            if (len && ((len == 3 && cp < 0x800) || (len == 4 && (cp < 0x10000 || cp > 0x10ffff)) ||
                        (cp >= 0xd800 && cp <= 0xdfff) || (cp >= 0x80 && cp <= 0x9f)))
                len = 0;
        }
        if (len == 0) {
            if (n + 4 >= cap)
                break;
            out[n++] = '\\';
            out[n++] = 'x';
            out[n++] = hex[c >> 4];
            out[n++] = hex[c & 15];
            p++;
            continue;
        }
        if (n + (size_t)len >= cap)
            break;
        memcpy(out + n, p, (size_t)len);
        n += (size_t)len;
        p += len;
    }
    out[n] = '\0';
}

/* Prints one message line to stderr: "NAME: " and the text, escaped. */
static void put_message(const char *text)
{
    size_t cap = 4 * strlen(text) + 1;
    char small[4096], *e = cap <= sizeof small ? small : malloc(cap);
    if (!e) {
        e = small;
        cap = sizeof small;
    }
    escape_into(e, cap, text);
    fprintf(stderr, "%s: %s\n", tool_name, e);
    if (e != small)
        free(e);
}

const char *tool_esc(const char *s)
{
    static char buf[4][4 * 4096 + 1];
    static int next;
    char *b = buf[next];
    next = (next + 1) % 4;
    escape_into(b, sizeof buf[0], s ? s : "(null)");
    return b;
}

void tool_error(const char *fmt, ...)
{
    va_list ap;
    char small[2048], *text = small;
    int n;
    va_start(ap, fmt);
    n = vsnprintf(small, sizeof small, fmt, ap);
    va_end(ap);
    if (n >= (int)sizeof small && (text = malloc((size_t)n + 1)) != NULL) {
        va_start(ap, fmt);
        vsnprintf(text, (size_t)n + 1, fmt, ap);
        va_end(ap);
    } else if (n >= (int)sizeof small) {
        text = small;
    }
    put_message(n < 0 ? "(a message that could not be formatted)" : text);
    if (text != small)
        free(text);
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
        tool_error("%s:%d: %s: %s (%s)", path, diag->line, diag->field, diag->message,
                   fsp_result_string(r));
    else if (diag && diag->line > 0)
        tool_error("%s:%d: %s (%s)", path, diag->line, diag->message, fsp_result_string(r));
    else if (diag && diag->message[0])
        tool_error("%s: %s%s%s (%s)", path, diag->field, diag->field[0] ? ": " : "",
                   diag->message, fsp_result_string(r));
    else
        tool_error("%s: %s", path, fsp_result_string(r));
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

/* The folder part of path ("." for none, "/" for the root) into out; -1 when too long. */
static int folder_of(const char *path, char *out, size_t cap)
{
    const char *slash = strrchr(path, '/');
    size_t n = slash ? (size_t)(slash - path) : 0;
    if (!slash)
        return snprintf(out, cap, ".") < (int)cap ? 0 : -1;
    if (n == 0)
        n = 1;
    if (n >= cap)
        return -1;
    memcpy(out, path, n);
    out[n] = '\0';
    return 0;
}

/* The longest file name the folder takes (NAME_MAX when the system does not say). */
static long name_max(const char *dir)
{
    long m = pathconf(dir, _PC_NAME_MAX);
#ifdef NAME_MAX
    return m > 0 ? m : NAME_MAX;
#else
    return m > 0 ? m : 255;
#endif
}

int tool_check_output(const char *path)
{
    char target[4096], dir[4096];
    const char *slash, *base;
    struct stat st;
    if (strlen(path) + 16 >= sizeof target) {
        tool_error("%s: path too long", path);
        return TOOL_EXIT_USAGE;
    }
    if (resolve_links(path, target, sizeof target - 16) != 0) {
        tool_error("%s: too many levels of symbolic links, or a link too long", path);
        return TOOL_EXIT_USAGE;
    }
    if (stat(target, &st) == 0 && !S_ISREG(st.st_mode)) {
        tool_error("%s: exists and is not a regular file; refusing to replace it", path);
        return TOOL_EXIT_USAGE;
    }
    slash = strrchr(target, '/');
    base = slash ? slash + 1 : target;
    if (!*base) {
        tool_error("%s: names a folder, not a file", path);
        return TOOL_EXIT_USAGE;
    }
    folder_of(target, dir, sizeof dir);
    if (stat(dir, &st) != 0) {
        tool_error("%s: the folder %s: %s", path, dir, strerror(errno));
        return TOOL_EXIT_USAGE;
    }
    if (!S_ISDIR(st.st_mode)) {
        tool_error("%s: %s is not a folder", path, dir);
        return TOOL_EXIT_USAGE;
    }
    if (access(dir, W_OK | X_OK) != 0) {
        tool_error("%s: the folder %s is not writable: %s", path, dir, strerror(errno));
        return TOOL_EXIT_USAGE;
    }
    if ((long)strlen(base) > name_max(dir)) {
        tool_error("%s: the name is %zu bytes, longer than the %ld its folder takes", path,
                   strlen(base), name_max(dir));
        return TOOL_EXIT_USAGE;
    }
    return 0;
}

int tool_check_input(const char *path)
{
    struct stat st;
    if (stat(path, &st) != 0 || access(path, R_OK) != 0) {
        tool_error("%s: %s", path, strerror(errno));
        return TOOL_EXIT_FAIL;
    }
    if (S_ISDIR(st.st_mode)) {
        tool_error("%s: is a directory", path);
        return TOOL_EXIT_FAIL;
    }
    return 0;
}

int tool_check_files(const char *const *outs, int nout, const char *const *ins, int nin)
{
    int i, k, rc;
    for (i = 0; i < nout; i++) {
        if (!outs[i])
            continue;
        for (k = 0; k < nin; k++)
            if (ins[k] && tool_same_file(outs[i], ins[k])) {
                tool_error("%s: the output is the input %s; refusing to overwrite it", outs[i],
                           ins[k]);
                return TOOL_EXIT_USAGE;
            }
        for (k = 0; k < i; k++)
            if (outs[k] && tool_same_file(outs[i], outs[k])) {
                tool_error("%s: two outputs are the same file (%s); give each its own name",
                           outs[i], outs[k]);
                return TOOL_EXIT_USAGE;
            }
        if ((rc = tool_check_output(outs[i])) != 0)
            return rc;
    }
    for (k = 0; k < nin; k++)
        if (ins[k] && (rc = tool_check_input(ins[k])) != 0)
            return rc;
    return 0;
}

/* ---- temporaries: registered while they exist, removed by a signal that ends the run ---- */

/* A slot holds a temporary file's name (or, during a group commit, an output renamed into
 * place by it) while `used` is set; the handler reads only these, with unlink(2). */
#define TOOL_MAX_TEMPS 32
static char temp_name[TOOL_MAX_TEMPS][4096];
static volatile sig_atomic_t temp_used[TOOL_MAX_TEMPS];
static pthread_mutex_t temp_lock = PTHREAD_MUTEX_INITIALIZER;
static int handlers_set;

static void on_fatal_signal(int sig)
{
    int k;
    for (k = 0; k < TOOL_MAX_TEMPS; k++)
        if (temp_used[k])
            unlink(temp_name[k]);
    signal(sig, SIG_DFL);
    raise(sig);
}

/* Installs the handler for the signals that end a run (once; a signal the run was started
 * ignoring stays ignored, as nohup wants). */
static void set_handlers(void)
{
    static const int sigs[] = { SIGINT, SIGTERM, SIGHUP, SIGPIPE, SIGQUIT };
    size_t k;
    if (handlers_set)
        return;
    handlers_set = 1;
    for (k = 0; k < sizeof sigs / sizeof sigs[0]; k++) {
        struct sigaction sa, old;
        if (sigaction(sigs[k], NULL, &old) != 0 || old.sa_handler == SIG_IGN)
            continue;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = on_fatal_signal;
        sigemptyset(&sa.sa_mask);
        sigaction(sigs[k], &sa, NULL);
    }
}

/* The slot of a new temporary (-1 when all are taken: it is then not removed by a signal). */
static int temp_register(const char *name)
{
    int k, got = -1;
    pthread_mutex_lock(&temp_lock);
    set_handlers();
    for (k = 0; k < TOOL_MAX_TEMPS && got < 0; k++)
        if (!temp_used[k]) {
            snprintf(temp_name[k], sizeof temp_name[k], "%s", name);
            temp_used[k] = 1;
            got = k;
        }
    pthread_mutex_unlock(&temp_lock);
    return got;
}

static void temp_release(int slot)
{
    if (slot >= 0 && slot < TOOL_MAX_TEMPS)
        temp_used[slot] = 0;
}

/* Points the slot at another name (an output just renamed into place): cleared first so
 * the handler never reads a name half written. */
static void temp_rename(int slot, const char *name)
{
    if (slot < 0 || slot >= TOOL_MAX_TEMPS)
        return;
    temp_used[slot] = 0;
    snprintf(temp_name[slot], sizeof temp_name[slot], "%s", name);
    temp_used[slot] = 1;
}

int tool_out_open(tool_out *o, const char *path)
{
    const char *slash, *base;
    size_t dirlen;
    int fd, k;
    struct stat st;
    char dir[4096];
    memset(o, 0, sizeof *o);
    o->slot = -1;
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
    base = o->target + dirlen;
    memcpy(o->tmp, o->target, dirlen);
    /* ".NAME.XXXXXX" beside the target; a name too long for that gets a short one, so any
     * name the folder takes can be written. */
    folder_of(o->target, dir, sizeof dir);
    if ((long)strlen(base) + 8 <= name_max(dir))
        snprintf(o->tmp + dirlen, sizeof o->tmp - dirlen, ".%s.XXXXXX", base);
    else
        snprintf(o->tmp + dirlen, sizeof o->tmp - dirlen, ".fsp.XXXXXX");
    /* Signals are held while the file is made and registered: none leaves it unnamed. */
    {
        sigset_t all, old;
        sigfillset(&all);
        pthread_sigmask(SIG_BLOCK, &all, &old);
        fd = mkstemp(o->tmp);
        if (fd >= 0)
            o->slot = temp_register(o->tmp);
        pthread_sigmask(SIG_SETMASK, &old, NULL);
    }
    if (fd < 0) {
        tool_error("%s: cannot create a temporary file beside it: %s", path, strerror(errno));
        o->tmp[0] = '\0';
        return -1;
    }
    o->f = fdopen(fd, "wb");
    if (!o->f) {
        close(fd);
        unlink(o->tmp);
        temp_release(o->slot);
        o->slot = -1;
        tool_error("%s: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}

/* Removes the temporary file and forgets it. */
static void drop_temp(tool_out *o)
{
    if (o->tmp[0])
        unlink(o->tmp);
    o->tmp[0] = '\0';
    temp_release(o->slot);
    o->slot = -1;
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
        drop_temp(o);
        return -1;
    }
    return 0;
}

int tool_out_commit_all(tool_out *const *outs, int n)
{
    mode_t m;
    int i, k, bad = 0;
    sigset_t all, old;
    for (i = 0; i < n; i++)
        if (outs[i]->f && tool_out_close(outs[i]) != 0)
            bad = 1;
    if (!bad)
        for (i = 0; i < n; i++)
            if (!outs[i]->tmp[0])
                bad = 1; /* closed, and failed, before */
    if (bad) {
        for (i = 0; i < n; i++)
            tool_out_abort(outs[i]);
        return -1;
    }
    /* mkstemp makes the file 0600: an output that replaces a file keeps that file's mode,
     * a new one is an ordinary file (0666 less the umask). */
    m = umask(0);
    umask(m);
    for (i = 0; i < n; i++)
        chmod(outs[i]->tmp, outs[i]->mode >= 0 ? (mode_t)outs[i]->mode : 0666 & ~m);
    for (i = 0; i < n; i++) {
        if (rename(outs[i]->tmp, outs[i]->target) != 0) {
            tool_error("%s: %s%s", outs[i]->path, strerror(errno),
                       i > 0 ? "; the outputs written with it are removed" : "");
            break;
        }
        /* Until the group is in place, a signal removes what is already renamed too. */
        sigfillset(&all);
        pthread_sigmask(SIG_BLOCK, &all, &old);
        temp_rename(outs[i]->slot, outs[i]->target);
        snprintf(outs[i]->tmp, sizeof outs[i]->tmp, "%s", outs[i]->target);
        pthread_sigmask(SIG_SETMASK, &old, NULL);
    }
    if (i < n) {
        for (k = 0; k < n; k++)
            drop_temp(outs[k]); /* before i: the renamed output; from i: its temporary */
        return -1;
    }
    for (k = 0; k < n; k++) {
        temp_release(outs[k]->slot);
        outs[k]->slot = -1;
        outs[k]->tmp[0] = '\0';
    }
    return 0;
}

int tool_out_commit(tool_out *o)
{
    return tool_out_commit_all(&o, 1);
}

void tool_out_abort(tool_out *o)
{
    if (o->f)
        fclose(o->f);
    o->f = NULL;
    drop_temp(o);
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

static double clock_ms(clockid_t id)
{
    struct timespec ts;
    if (clock_gettime(id, &ts) != 0)
        return 0;
    return 1e3 * (double)ts.tv_sec + 1e-6 * (double)ts.tv_nsec;
}

static int g_times = -1;
static double g_times_start;

int tool_times_on(void)
{
    if (g_times < 0) {
        const char *e = getenv("FACERENDER_TIMES");
        g_times = e && *e;
    }
    return g_times;
}

void tool_time_mark(const char *what)
{
    static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
    double now;
    if (!tool_times_on())
        return;
    now = 1e3 * tool_now();
    pthread_mutex_lock(&lock);
    if (g_times_start == 0)
        g_times_start = now;
    fprintf(stderr, "time: %-26s wall %8.1f ms  cpu %8.1f ms  thread %8.1f ms\n", what, now - g_times_start,
            clock_ms(CLOCK_PROCESS_CPUTIME_ID), clock_ms(CLOCK_THREAD_CPUTIME_ID));
    pthread_mutex_unlock(&lock);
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
    /* taken as written: strtol's leading blanks are refused as its trailing ones are */
    if (!*s || isspace((unsigned char)*s) || *e || errno || v < lo || v > hi)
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
    if (!*s || isspace((unsigned char)*s) || *e || errno || !isfinite(v))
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
