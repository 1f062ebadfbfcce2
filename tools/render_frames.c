/* tools/render_frames.c — the frames of `animate`: frame names from a printf-like
 * pattern, and the pipeline that encodes and writes frame n in a second thread while frame
 * n + 1 is drawn; the bytes of every file depend on its frame only. */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "render_job.h"
#include "tool.h"

/* ---- animate: frame names and the encoder thread ------------------------------------- */

/* The widest frame number a pattern may ask for (%064d): wider ones would only make names
 * longer than a file system takes, and the width must fit in an int. */
#define PATTERN_MAX_WIDTH 64

/* Checks that pattern holds exactly one %d conversion (flags 0 and a width up to
 * PATTERN_MAX_WIDTH allowed) and only %% otherwise; prints why not. */
int render_pattern_check(const char *pattern)
{
    const char *p;
    int conv = 0, bad = 0;
    for (p = pattern; *p; p++) {
        const char *digits;
        if (*p != '%')
            continue;
        p++;
        if (*p == '%')
            continue;
        while (*p == '0')
            p++;
        digits = p;
        while (*p >= '0' && *p <= '9')
            p++;
        if (p - digits > 2 || (p > digits && atoi(digits) > PATTERN_MAX_WIDTH)) {
            tool_error("%s: the frame number's width %.*s is above %d", pattern,
                       (int)(p - digits), digits, PATTERN_MAX_WIDTH);
            return -1;
        }
        if (*p != 'd') {
            bad = 1;
            break;
        }
        conv++;
    }
    if (bad || conv != 1) {
        tool_error("%s: the frame pattern needs exactly one %%d (like face_%%04d.png)", pattern);
        return -1;
    }
    return 0;
}

/* The file name of frame n: the pattern with its conversion expanded. */
static void pattern_name(char *out, size_t cap, const char *p, int n)
{
    size_t o = 0;
    for (; *p && o + 1 < cap; p++) {
        int zero = 0, width = 0;
        char num[32];
        int len, k;
        if (*p != '%') {
            out[o++] = *p;
            continue;
        }
        p++;
        if (*p == '%') {
            out[o++] = '%';
            continue;
        }
        while (*p == '0') {
            zero = 1;
            p++;
        }
        while (*p >= '0' && *p <= '9') {
            if (width <= PATTERN_MAX_WIDTH)
                width = width * 10 + (*p - '0');
            p++;
        }
        len = snprintf(num, sizeof num, "%d", n);
        for (k = len; k < width && o + 1 < cap; k++)
            out[o++] = zero ? '0' : ' ';
        for (k = 0; k < len && o + 1 < cap; k++)
            out[o++] = num[k];
    }
    out[o] = '\0';
}

typedef struct encoder {
    pthread_mutex_t mu;
    pthread_cond_t cv;
    fsp_image img[2];
    int frame[2];
    int busy[2];
    int quit, failed;
    const char *pattern;
    int compression;
    double t_encode, t_write;
    int written;
} encoder;

static void *encoder_main(void *arg)
{
    encoder *e = arg;
    tool_membuf m = { NULL, 0, 0 };
    int next = 0;
    for (;;) {
        char path[4096];
        double t0, t1;
        int rc;
        pthread_mutex_lock(&e->mu);
        while (!e->busy[next] && !e->quit)
            pthread_cond_wait(&e->cv, &e->mu);
        if (!e->busy[next]) {
            pthread_mutex_unlock(&e->mu);
            break;
        }
        pthread_mutex_unlock(&e->mu);
        pattern_name(path, sizeof path, e->pattern, e->frame[next]);
        t0 = tool_now();
        rc = render_encode(&m, &e->img[next], e->compression, path);
        t1 = tool_now();
        if (rc == 0)
            rc = render_write_file(path, &m);
        pthread_mutex_lock(&e->mu);
        e->t_encode += t1 - t0;
        e->t_write += tool_now() - t1;
        e->busy[next] = 0;
        if (rc)
            e->failed = 1;
        else
            e->written++;
        pthread_cond_broadcast(&e->cv);
        pthread_mutex_unlock(&e->mu);
        if (rc)
            break;
        next ^= 1;
    }
    tool_membuf_free(&m);
    return NULL;
}

int render_job_animate(render_job *j, const render_seq *seq, int first, int last)
{
    encoder e;
    pthread_t th;
    tool_progress prog;
    fsp_render_times t, sum;
    double t_pose = 0, start = tool_now();
    fsp_mask *posed = malloc(sizeof *posed);
    int n, slot = 0, rc = 0, k;
    if (!posed) {
        tool_error("out of memory");
        return -1;
    }
    if (render_pattern_check(j->o.out)) {
        free(posed);
        return -1;
    }
    memset(&e, 0, sizeof e);
    memset(&sum, 0, sizeof sum);
    e.pattern = j->o.out;
    e.compression = j->o.compression;
    for (k = 0; k < 2; k++)
        if (render_image_alloc(&e.img[k], j->o.width, j->o.height, j->kind)) {
            if (k)
                free(e.img[0].rgba), free(e.img[0].z);
            free(posed);
            return -1;
        }
    pthread_mutex_init(&e.mu, NULL);
    pthread_cond_init(&e.cv, NULL);
    if (pthread_create(&th, NULL, encoder_main, &e) != 0) {
        tool_error("cannot start the encoder thread");
        rc = -1;
        goto done;
    }
    tool_progress_begin(&prog, last - first + 1, j->o.quiet);
    for (n = first; n <= last; n++) {
        double t0 = tool_now();
        int failed;
        if (render_seq_pose(seq, n, &j->o.pose, posed)) {
            rc = -1;
            break;
        }
        t_pose += tool_now() - t0;
        pthread_mutex_lock(&e.mu);
        while (e.busy[slot] && !e.failed)
            pthread_cond_wait(&e.cv, &e.mu);
        failed = e.failed;
        pthread_mutex_unlock(&e.mu);
        if (failed || render_job_draw_into(j, posed, 0, &e.img[slot], &t)) {
            rc = -1;
            break;
        }
        sum.tessellate += t.tessellate;
        sum.draw += t.draw;
        sum.read += t.read;
        pthread_mutex_lock(&e.mu);
        e.frame[slot] = n;
        e.busy[slot] = 1;
        pthread_cond_broadcast(&e.cv);
        while (j->o.no_overlap && e.busy[slot] && !e.failed)
            pthread_cond_wait(&e.cv, &e.mu);
        pthread_mutex_unlock(&e.mu);
        slot ^= 1;
        tool_progress_step(&prog, n - first + 1, "animate");
    }
    pthread_mutex_lock(&e.mu);
    e.quit = 1;
    pthread_cond_broadcast(&e.cv);
    pthread_mutex_unlock(&e.mu);
    pthread_join(th, NULL);
    tool_progress_end(&prog);
    if (e.failed)
        rc = -1;
    if (j->o.timing) {
        int frames = e.written > 0 ? e.written : 1;
        fprintf(stderr,
                "timing: %d frames in %.3f s; per frame (ms): pose+tessellate %.2f draw %.2f "
                "read %.2f encode %.2f write %.2f\n",
                e.written, tool_now() - start, 1e3 * (t_pose + sum.tessellate) / frames,
                1e3 * sum.draw / frames, 1e3 * sum.read / frames, 1e3 * e.t_encode / frames,
                1e3 * e.t_write / frames);
    }
done:
    pthread_mutex_destroy(&e.mu);
    pthread_cond_destroy(&e.cv);
    for (k = 0; k < 2; k++) {
        free(e.img[k].rgba);
        free(e.img[k].z);
    }
    free(posed);
    return rc;
}
