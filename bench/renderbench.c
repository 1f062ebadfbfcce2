/* bench/renderbench.c — frames per second of `facerender animate` against a bare loop, in
 * the same run, on the same triangles and with the same PNG settings.
 *
 * The bare loop is what any program must do to make these files: one OSMesa context, a
 * multisampled FBO, the tessellated mask uploaded once, and per frame clear, draw, resolve,
 * glReadPixels, libpng encode and fwrite. `facerender animate` additionally starts a
 * process, reads the mask and the sequence, poses and tessellates every frame, cuts the
 * holes, shades with two lights and a texture lookup, and writes each file to a temporary
 * name that it renames; it also overlaps encoding frame n with drawing frame n + 1.
 *
 * Prints one CSV row per case (the median of --repeat runs) and, last, `overhead N%`:
 * animate's wall time over the bare loop's, minus one. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include "facespline/render.h"
#include "files.h"
#include "tool.h"

typedef struct stages {
    double total, pose, draw, read, encode, write;
} stages;

static int file_sink(void *user, const char *data, size_t len)
{
    return fwrite(data, 1, len, (FILE *)user) == len ? 0 : -1;
}


static const char *bare_vs =
    "#version 330 core\n"
    "layout(location = 0) in vec3 p;\n"
    "layout(location = 1) in vec3 n;\n"
    "uniform mat4 mvp;\n"
    "out vec3 vn;\n"
    "void main() { vn = n; gl_Position = mvp * vec4(p, 1.0); }\n";
static const char *bare_fs =
    "#version 330 core\n"
    "in vec3 vn;\n"
    "out vec4 c;\n"
    "void main() { float d = abs(dot(normalize(vn), vec3(0.0, 0.0, 1.0)));\n"
    "  c = vec4(vec3(0.2 + 0.8 * d) * vec3(0.87, 0.67, 0.56), 1.0); }\n";

static GLuint shader(GLenum type, const char *src)
{
    GLuint s = glCreateShader(type);
    glShaderSource(s, 1, &src, NULL);
    glCompileShader(s);
    return s;
}

/* The bare loop: everything a minimal program needs to write the same PNGs. */
static int bare_loop(const fsp_mask *mask, int w, int h, int samples, int frames,
                     int compression, const char *dir, stages *st)
{
    int nu = FSP_TESS_DEFAULT_NU, nw = FSP_TESS_DEFAULT_NW, nv = fsp_tess_vertex_count(nu, nw), ntri, f;
    float *pos = malloc((size_t)nv * 3 * sizeof(float)), *nrm = malloc((size_t)nv * 3 * sizeof(float));
    uint32_t *idx = malloc((size_t)fsp_tess_index_count(nu, nw) * sizeof(uint32_t));
    unsigned char *px = malloc((size_t)w * (size_t)h * 4), osbuf[64];
    int attr[] = { OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_PROFILE,
                   OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 3,
                   OSMESA_CONTEXT_MINOR_VERSION, 3, 0 };
    OSMesaContext ctx;
    GLuint fbo[2], rb[3], vao, vbo[3], prog;
    fsp_tess t;
    fsp_camera cam;
    float mvp[16];
    double t0 = tool_now(), a, b;
    tool_membuf m = { NULL, 0, 0 };
    fsp_png_desc pd;
    memset(st, 0, sizeof *st);
    if (!pos || !nrm || !idx || !px)
        return -1;
    ctx = OSMesaCreateContextAttribs(attr, NULL);
    if (!ctx || !OSMesaMakeCurrent(ctx, osbuf, GL_UNSIGNED_BYTE, 4, 4))
        return -1;
    glGenFramebuffers(2, fbo);
    glGenRenderbuffers(3, rb);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo[0]);
    glBindRenderbuffer(GL_RENDERBUFFER, rb[0]);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, w, h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb[0]);
    glBindRenderbuffer(GL_RENDERBUFFER, rb[1]);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT24, w, h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb[1]);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo[1]);
    glBindRenderbuffer(GL_RENDERBUFFER, rb[2]);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb[2]);
    prog = glCreateProgram();
    glAttachShader(prog, shader(GL_VERTEX_SHADER, bare_vs));
    glAttachShader(prog, shader(GL_FRAGMENT_SHADER, bare_fs));
    glLinkProgram(prog);
    /* The same triangles, tessellated once. */
    memset(&t, 0, sizeof t);
    t.nu = nu;
    t.nw = nw;
    t.positions = pos;
    t.normals = nrm;
    t.indices = idx;
    ntri = fsp_mask_tessellate(mask, &t);
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(3, vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo[0]);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)((size_t)nv * 12), pos, GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, NULL);
    glBindBuffer(GL_ARRAY_BUFFER, vbo[1]);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)((size_t)nv * 12), nrm, GL_STATIC_DRAW);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 0, NULL);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, vbo[2]);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, (GLsizeiptr)((size_t)ntri * 12), idx, GL_STATIC_DRAW);
    /* A simple orthographic frame of the mask's bounding box. */
    fsp_camera_frame_mask(&cam, mask);
    memset(mvp, 0, sizeof mvp);
    mvp[0] = (float)(cam.x[0] / cam.radius);
    mvp[4] = (float)(cam.x[1] / cam.radius);
    mvp[8] = (float)(cam.x[2] / cam.radius);
    mvp[1] = (float)(-cam.y[0] / cam.radius);
    mvp[5] = (float)(-cam.y[1] / cam.radius);
    mvp[9] = (float)(-cam.y[2] / cam.radius);
    mvp[2] = (float)(-cam.z[0] / cam.radius);
    mvp[6] = (float)(-cam.z[1] / cam.radius);
    mvp[10] = (float)(-cam.z[2] / cam.radius);
    mvp[12] = (float)(-(cam.x[0] * cam.target[0] + cam.x[1] * cam.target[1] + cam.x[2] * cam.target[2]) / cam.radius);
    mvp[13] = (float)((cam.y[0] * cam.target[0] + cam.y[1] * cam.target[1] + cam.y[2] * cam.target[2]) / cam.radius);
    mvp[14] = (float)((cam.z[0] * cam.target[0] + cam.z[1] * cam.target[1] + cam.z[2] * cam.target[2]) / cam.radius);
    mvp[15] = 1.0f;
    glUseProgram(prog);
    glUniformMatrix4fv(glGetUniformLocation(prog, "mvp"), 1, GL_FALSE, mvp);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    pd.compression = compression;
    for (f = 0; f < frames; f++) {
        char path[4096];
        fsp_image img;
        FILE *out;
        a = tool_now();
        glBindFramebuffer(GL_FRAMEBUFFER, fbo[0]);
        glViewport(0, 0, w, h);
        glClearColor(0.875f, 0.89f, 0.918f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glEnable(GL_DEPTH_TEST);
        glDrawElements(GL_TRIANGLES, 3 * ntri, GL_UNSIGNED_INT, NULL);
        glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo[0]);
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo[1]);
        glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
        glFinish();
        b = tool_now();
        st->draw += b - a;
        glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo[1]);
        glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, px);
        a = tool_now();
        st->read += a - b;
        img.width = w;
        img.height = h;
        img.kind = FSP_PIXEL_U8;
        img.rgba = px;
        img.z = NULL;
        m.len = 0;
        fsp_png_encode(&img, &pd, tool_membuf_sink, &m, NULL);
        b = tool_now();
        st->encode += b - a;
        snprintf(path, sizeof path, "%s/bare_%04d.png", dir, f);
        out = fopen(path, "wb");
        if (!out || file_sink(out, m.data, m.len) != 0 || fclose(out) != 0)
            return -1;
        st->write += tool_now() - b;
    }
    st->total = tool_now() - t0;
    OSMesaMakeCurrent(NULL, NULL, 0, 0, 0);
    OSMesaDestroyContext(ctx);
    free(pos);
    free(nrm);
    free(idx);
    free(px);
    tool_membuf_free(&m);
    return 0;
}

static int run_animate(const char *fr, const char *dir, int w, int h, int samples, int frames,
                       int compression, int overlap, stages *st)
{
    char cmd[16384], line[512];
    double t0;
    FILE *f;
    int rc;
    memset(st, 0, sizeof *st);
    snprintf(cmd, sizeof cmd,
             "'%s' animate '%s/face.fsm' '%s/seq.fsq' -o '%s/anim_%%04d.png' --size %dx%d "
             "--samples %d --frames 0:%d --compression %d --no-texture --quiet --timing %s"
             "2>'%s/timing.txt'",
             fr, dir, dir, dir, w, h, samples, frames - 1, compression < 0 ? 1 : compression,
             overlap ? "" : "--no-overlap ", dir);
    t0 = tool_now();
    rc = system(cmd);
    st->total = tool_now() - t0;
    if (rc != 0) {
        tool_error("renderbench: '%s' failed", cmd);
        return -1;
    }
    snprintf(cmd, sizeof cmd, "%s/timing.txt", dir);
    f = fopen(cmd, "r");
    if (!f)
        return -1;
    while (fgets(line, sizeof line, f)) {
        int n;
        double secs;
        if (sscanf(line,
                   "timing: %d frames in %lf s; per frame (ms): pose+tessellate %lf draw %lf "
                   "read %lf encode %lf write %lf",
                   &n, &secs, &st->pose, &st->draw, &st->read, &st->encode, &st->write) == 7) {
            st->pose *= 1e-3 * n;
            st->draw *= 1e-3 * n;
            st->read *= 1e-3 * n;
            st->encode *= 1e-3 * n;
            st->write *= 1e-3 * n;
        }
    }
    fclose(f);
    return 0;
}

static void row(const char *name, int frames, int w, int h, int samples, const stages *s)
{
    printf("%s,%d,%dx%d,%d,%.3f,%.1f,%.2f,%.2f,%.2f,%.2f,%.2f\n", name, frames, w, h, samples,
           s->total, frames / s->total, 1e3 * s->pose / frames, 1e3 * s->draw / frames,
           1e3 * s->read / frames, 1e3 * s->encode / frames, 1e3 * s->write / frames);
}

int main(int argc, char **argv)
{
    static fsp_mask mask;
    int frames = 60, w = 512, h = 512, samples = 4, compression = -1, repeat = 3, i, k;
    char dir[] = "/tmp/renderbench_XXXXXX", path[4096], fr[4096];
    stages sa[16], sb[16], sc[16], ma, mb, mc;
    double v[16];
    FILE *f;
    tool_name = "renderbench";
    snprintf(fr, sizeof fr, "%s", argv[0]);
    {
        char *s = strrchr(fr, '/');
        if (s)
            strcpy(s + 1, "facerender");
        else
            strcpy(fr, "./facerender");
    }
    for (i = 1; i < argc; i++) {
        long n;
        const char *a = argv[i], *val = i + 1 < argc ? argv[i + 1] : "";
        if (!strcmp(a, "--frames") && !tool_parse_int(val, 1, 100000, &n)) {
            frames = (int)n;
            i++;
        } else if (!strcmp(a, "--size") && sscanf(val, "%dx%d", &w, &h) == 2 && w > 0 && h > 0 &&
                   w <= 4096 && h <= 4096) {
            i++;
        } else if (!strcmp(a, "--samples") && !tool_parse_int(val, 1, 16, &n)) {
            samples = (int)n;
            i++;
        } else if (!strcmp(a, "--compression") && !tool_parse_int(val, 0, 9, &n)) {
            compression = (int)n;
            i++;
        } else if (!strcmp(a, "--repeat") && !tool_parse_int(val, 1, 15, &n)) {
            repeat = (int)n;
            i++;
        } else if (!strcmp(a, "--facerender") && *val) {
            snprintf(fr, sizeof fr, "%s", val);
            i++;
        } else {
            fprintf(stderr, "usage: renderbench [--frames N] [--size WxH] [--samples N] "
                            "[--compression 0..9] [--repeat R] [--facerender PATH]\n");
            return 2;
        }
    }
    if (!mkdtemp(dir)) {
        tool_error("cannot make a temporary folder");
        return 1;
    }
    if (tool_synth_mask(&mask) != 0)
        return 1;
    snprintf(path, sizeof path, "%s/face.fsm", dir);
    f = fopen(path, "w");
    if (!f || fsp_mask_write(&mask, file_sink, f) != FSP_OK || fclose(f) != 0) {
        tool_error("%s: cannot write", path);
        return 1;
    }
    snprintf(path, sizeof path, "%s/seq.fsq", dir);
    f = fopen(path, "w");
    if (!f)
        return 1;
    fprintf(f, "facespline-seq 1\nfps 25\nkey 0 neutral\nkey %.6f neutral\n", (frames - 1) / 25.0);
    fclose(f);

    for (k = 0; k < repeat; k++) {
        if (run_animate(fr, dir, w, h, samples, frames, compression, 1, &sa[k]) ||
            bare_loop(&mask, w, h, samples, frames, compression, dir, &sb[k]) ||
            run_animate(fr, dir, w, h, samples, frames, compression, 0, &sc[k])) {
            tool_error("a run failed");
            return 1;
        }
    }
#define MED(field, arr, out)                          \
    do {                                              \
        for (k = 0; k < repeat; k++)                  \
            v[k] = arr[k].field;                      \
        out.field = tool_median(v, repeat);                \
    } while (0)
    MED(total, sa, ma); MED(pose, sa, ma); MED(draw, sa, ma); MED(read, sa, ma);
    MED(encode, sa, ma); MED(write, sa, ma);
    MED(total, sb, mb); MED(pose, sb, mb); MED(draw, sb, mb); MED(read, sb, mb);
    MED(encode, sb, mb); MED(write, sb, mb);
    MED(total, sc, mc); MED(pose, sc, mc); MED(draw, sc, mc); MED(read, sc, mc);
    MED(encode, sc, mc); MED(write, sc, mc);
#undef MED
    printf("case,frames,size,samples,seconds,fps,pose_tessellate_ms,draw_ms,read_ms,encode_ms,"
           "write_ms\n");
    row("animate", frames, w, h, samples, &ma);
    row("animate_no_overlap", frames, w, h, samples, &mc);
    row("bare", frames, w, h, samples, &mb);
    printf("# median of %d runs; PNG zlib level %d; animate's seconds include process start\n"
           "# and reading the mask and sequence; animate overlaps encoding frame n with drawing\n"
           "# frame n + 1 (its draw time then includes waiting for the shared cores);\n"
           "# animate_no_overlap does not; overhead is animate against bare\n",
           repeat, compression < 0 ? 1 : compression);
    snprintf(path, sizeof path, "rm -rf '%s'", dir);
    if (system(path) != 0)
        tool_error("could not remove %s", dir);
    printf("overhead %.0f%%\n", 100.0 * (ma.total / mb.total - 1.0));
    return 0;
}
