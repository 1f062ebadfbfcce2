/* src/render/render.c — the OSMesa context, framebuffers, shaders and drawing. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "facespline/render.h"
#include "gl_int.h"
#include "render_int.h"

/* Every OpenGL and OSMesa call goes through the table fspi_gl_load fills (gl_int.h): a
 * renderer exists only once it has. */
static const fspi_gl_table *const gl = &fspi_gl;

/* Attribute locations, bound before linking (GLSL 1.30 has no layout qualifiers). */
enum { A_POS, A_NRM, A_TEX, A_UW };

struct fsp_renderer {
    OSMesaContext ctx;
    unsigned char osbuf[4 * 4 * 4]; /* OSMesa needs a drawable; we draw into FBOs */
    int width, height, samples, core;
    fsp_pixel_kind kind;
    GLuint ms_fbo, ms_color, ms_depth;     /* multisampled drawing */
    GLuint res_fbo, res_color;             /* resolved colour, read back */
    GLuint z_fbo, z_color, z_depth;        /* single-sample eye depth (F32 only) */
    /* The skin programs, compiled with and without the hole test and the texture lookup
     * (index trim + 2 * textured). llvmpipe's multisampled path is much slower for a
     * shader that may discard, so only the cells of the mesh that touch a hole are drawn
     * with a trim variant. */
    struct skin_prog {
        GLuint p;
        GLint view, proj, mode, albedo, key, fill, tex, trim, lambert;
    } skin[4]; /* index: trim + 2 * textured */
    GLuint flat;
    GLuint vao, vbo[4], ibo, net_vao, net_vbo;
    GLuint tex_skin, tex_trim, tex_scan;
    int has_texture;
    int trims_valid, ntrims;
    fsp_trim trims[FSP_TRIM_MAX];
    unsigned char *trim_img;
    float *pos, *nrm, *tex, *uw;           /* tessellation, CPU side */
    uint32_t *idx;
    int tess_cap_v, tess_cap_i;
    void *plan_mem;                        /* the core's tessellation plan */
    size_t plan_cap;
    fsp_tess_plan *plan;
    int ibo_nu, ibo_nw;                    /* the mask triangles in ibo (0: none) */
    int ibo_holes;                         /* ibo was sorted for holes */
    int n_plain, n_edge, n_inside;         /* triangles: away from, across, inside holes */
    float view[16], proj[16];
    float background[4];
    int batch;                             /* triangles a draw call (fspi_render_set_batch) */
    char info[320];
};

void fspi_render_set_batch(fsp_renderer *r, int triangles)
{
    r->batch = triangles;
}

void fspi_render_diag(fsp_diag *diag, const char *field, const char *fmt, ...)
{
    va_list ap;
    if (!diag)
        return;
    memset(diag, 0, sizeof *diag);
    diag->index = -1;
    snprintf(diag->field, sizeof diag->field, "%s", field);
    va_start(ap, fmt);
    vsnprintf(diag->message, sizeof diag->message, fmt, ap);
    va_end(ap);
}

void fsp_renderer_release(fsp_renderer *r)
{
    if (r && gl->OSMesaGetCurrentContext() == r->ctx)
        gl->OSMesaMakeCurrent(NULL, NULL, 0, 0, 0);
}

/* Makes r's context current only when it is not: each OSMesaMakeCurrent call allocates. */
static void make_current(fsp_renderer *r)
{
    if (gl->OSMesaGetCurrentContext() != r->ctx)
        gl->OSMesaMakeCurrent(r->ctx, r->osbuf, GL_UNSIGNED_BYTE, 4, 4);
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static const char *vs_src =
    "in vec3 a_pos;\n"
    "in vec3 a_nrm;\n"
    "in vec2 a_tex;\n"
    "in vec2 a_uw;\n"
    "uniform mat4 u_view;\n"
    "uniform mat4 u_proj;\n"
    "out vec3 v_pos;\n"
    "out vec3 v_nrm;\n"
    "out vec2 v_tex;\n"
    "out vec2 v_uw;\n"
    "void main() {\n"
    "  vec4 e = u_view * vec4(a_pos, 1.0);\n"
    "  v_pos = e.xyz;\n"
    "  v_nrm = mat3(u_view) * a_nrm;\n"
    "  v_tex = a_tex;\n"
    "  v_uw = vec2(a_uw.y / 13.0, a_uw.x / 10.0);\n"
    "  gl_Position = u_proj * e;\n"
    "}\n";

/* Blinn–Phong with a key and a fill light in eye space; mode 1 writes the eye depth. */
static const char *fs_src =
    "in vec3 v_pos;\n"
    "in vec3 v_nrm;\n"
    "in vec2 v_tex;\n"
    "in vec2 v_uw;\n"
    "uniform sampler2D u_tex;\n"
    "uniform sampler2D u_trim;\n"
    "uniform int u_mode;\n"
    "uniform int u_lambert;\n"
    "uniform vec3 u_albedo;\n"
    "uniform vec3 u_key;\n"
    "uniform vec3 u_fill;\n"
    "out vec4 o_color;\n"
    "/* x^40 by squaring: llvmpipe's pow is exp2(log2), several times dearer. */\n"
    "float spec40(float x) {\n"
    "  float x2 = x * x, x4 = x2 * x2, x8 = x4 * x4, x16 = x8 * x8;\n"
    "  return x16 * x16 * x8;\n"
    "}\n"
    "void main() {\n"
    "#ifdef TRIM\n"
    "  if (texture(u_trim, v_uw).r < 0.5) discard;\n"
    "#endif\n"
    "  if (u_mode == 1) { o_color = vec4(-v_pos.z, 0.0, 0.0, 1.0); return; }\n"
    "  vec3 n = normalize(v_nrm);\n"
    "  if (!gl_FrontFacing) n = -n;\n"
    "  vec3 v = normalize(-v_pos);\n"
    "#ifdef TEXTURE\n"
    "  vec3 albedo = texture(u_tex, v_tex).rgb;\n"
    "#else\n"
    "  vec3 albedo = u_albedo;\n"
    "#endif\n"
    "  float dk = max(dot(n, u_key), 0.0);\n"
    "  if (u_lambert != 0) { o_color = vec4(albedo * (0.15 + 0.85 * dk), 1.0); return; }\n"
    "  float df = max(dot(n, u_fill), 0.0);\n"
    "  float sk = spec40(max(dot(n, normalize(u_key + v)), 0.0)) * step(0.0, dk);\n"
    "  float sf = spec40(max(dot(n, normalize(u_fill + v)), 0.0)) * step(0.0, df);\n"
    "  vec3 c = albedo * (0.18 + 0.78 * dk + 0.30 * df) + vec3(0.16 * sk + 0.05 * sf);\n"
    "  o_color = vec4(min(c, vec3(1.0)), 1.0);\n"
    "}\n";

static const char *flat_vs_src =
    "in vec3 a_pos;\n"
    "in vec3 a_nrm;\n"
    "out vec3 v_col;\n"
    "void main() { v_col = a_nrm; gl_Position = vec4(a_pos, 1.0); }\n";
static const char *flat_fs_src =
    "in vec3 v_col;\n"
    "out vec4 o_color;\n"
    "void main() { o_color = vec4(v_col, 1.0); }\n";

static GLuint compile(GLenum type, const char *version, const char *defs, const char *src,
                      fsp_diag *diag)
{
    GLuint s = gl->glCreateShader(type);
    const char *parts[3];
    GLint ok = 0;
    parts[0] = version;
    parts[1] = defs;
    parts[2] = src;
    gl->glShaderSource(s, 3, parts, NULL);
    gl->glCompileShader(s);
    gl->glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[512];
        gl->glGetShaderInfoLog(s, (GLsizei)sizeof log, NULL, log);
        fspi_render_diag(diag, "shader", "%s", log);
        gl->glDeleteShader(s);
        return 0;
    }
    return s;
}

static GLuint link_program(const char *version, const char *defs, const char *vs, const char *fs,
                           fsp_diag *diag)
{
    GLuint v = compile(GL_VERTEX_SHADER, version, "", vs, diag), f, p;
    GLint ok = 0;
    if (!v)
        return 0;
    f = compile(GL_FRAGMENT_SHADER, version, defs, fs, diag);
    if (!f) {
        gl->glDeleteShader(v);
        return 0;
    }
    p = gl->glCreateProgram();
    gl->glAttachShader(p, v);
    gl->glAttachShader(p, f);
    gl->glBindAttribLocation(p, A_POS, "a_pos");
    gl->glBindAttribLocation(p, A_NRM, "a_nrm");
    gl->glBindAttribLocation(p, A_TEX, "a_tex");
    gl->glBindAttribLocation(p, A_UW, "a_uw");
    gl->glBindFragDataLocation(p, 0, "o_color");
    gl->glLinkProgram(p);
    gl->glDeleteShader(v);
    gl->glDeleteShader(f);
    gl->glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[512];
        gl->glGetProgramInfoLog(p, (GLsizei)sizeof log, NULL, log);
        fspi_render_diag(diag, "shader", "%s", log);
        gl->glDeleteProgram(p);
        return 0;
    }
    return p;
}

/* Skin program variant k (trim + 2 * textured), compiled on first use. 0 or -1. */
static int skin_prog_get(fsp_renderer *r, int k, fsp_diag *diag)
{
    static const char *const defs[4] = { "", "#define TRIM 1\n", "#define TEXTURE 1\n",
                                         "#define TRIM 1\n#define TEXTURE 1\n" };
    struct skin_prog *sp = &r->skin[k];
    if (sp->p)
        return 0;
    sp->p = link_program(r->core ? "#version 330 core\n" : "#version 130\n", defs[k], vs_src,
                         fs_src, diag);
    if (!sp->p)
        return -1;
    sp->view = gl->glGetUniformLocation(sp->p, "u_view");
    sp->proj = gl->glGetUniformLocation(sp->p, "u_proj");
    sp->mode = gl->glGetUniformLocation(sp->p, "u_mode");
    sp->albedo = gl->glGetUniformLocation(sp->p, "u_albedo");
    sp->key = gl->glGetUniformLocation(sp->p, "u_key");
    sp->fill = gl->glGetUniformLocation(sp->p, "u_fill");
    sp->tex = gl->glGetUniformLocation(sp->p, "u_tex");
    sp->trim = gl->glGetUniformLocation(sp->p, "u_trim");
    sp->lambert = gl->glGetUniformLocation(sp->p, "u_lambert");
    return 0;
}

static GLenum color_format(fsp_pixel_kind k)
{
    return k == FSP_PIXEL_U8 ? GL_RGBA8 : k == FSP_PIXEL_U16 ? GL_RGBA16 : GL_RGBA32F;
}

static int check_fbo(const char *what, fsp_diag *diag)
{
    GLenum st = gl->glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (st != GL_FRAMEBUFFER_COMPLETE) {
        fspi_render_diag(diag, what, "framebuffer incomplete (status 0x%x)", (unsigned)st);
        return -1;
    }
    return 0;
}

static OSMesaContext make_context(int core)
{
    int attr[] = { OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_PROFILE,
                   core ? OSMESA_CORE_PROFILE : OSMESA_COMPAT_PROFILE,
                   OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION,
                   core ? 3 : 0, 0 };
    return gl->OSMesaCreateContextAttribs(attr, NULL);
}

fsp_result fsp_renderer_create(fsp_renderer **out, const fsp_renderer_desc *desc, fsp_diag *diag)
{
    fsp_renderer *r;
    GLint max_samples = 1, max_rb = 0, major = 0;
    const char *version;
    int w = desc && desc->width ? desc->width : FSP_RENDER_DEFAULT_SIZE;
    int h = desc && desc->height ? desc->height : FSP_RENDER_DEFAULT_SIZE;
    int samples = desc && desc->samples ? desc->samples : FSP_RENDER_DEFAULT_SAMPLES;
    GLenum fmt;

    if (w < 1 || h < 1 || w > FSP_RENDER_MAX_SIZE || h > FSP_RENDER_MAX_SIZE) {
        fspi_render_diag(diag, "size", "%dx%d is outside 1..%d on a side", w, h, FSP_RENDER_MAX_SIZE);
        return FSP_E_RANGE;
    }
    if (samples < 1 || samples > 64) {
        fspi_render_diag(diag, "samples", "%d samples: expected 1..64", samples);
        return FSP_E_RANGE;
    }
    if (fspi_gl_load(diag) != 0)
        return FSP_E_UNSUPPORTED;
    r = calloc(1, sizeof *r);
    if (!r) {
        fspi_render_diag(diag, "renderer", "out of memory");
        return FSP_E_NOMEM;
    }
    r->width = w;
    r->height = h;
    r->kind = desc ? desc->pixels : FSP_PIXEL_U8;
    r->core = !(desc && desc->force_compat);
    r->ctx = r->core ? make_context(1) : NULL;
    if (!r->ctx) {
        r->core = 0;
        r->ctx = make_context(0);
    }
    if (!r->ctx) {
        fspi_render_diag(diag, "OSMesa", "no OpenGL context (neither 3.3 core nor compatibility)");
        free(r);
        return FSP_E_UNSUPPORTED;
    }
    if (!gl->OSMesaMakeCurrent(r->ctx, r->osbuf, GL_UNSIGNED_BYTE, 4, 4)) {
        fspi_render_diag(diag, "OSMesa", "OSMesaMakeCurrent failed");
        gl->OSMesaDestroyContext(r->ctx);
        free(r);
        return FSP_E_UNSUPPORTED;
    }
    version = (const char *)gl->glGetString(GL_VERSION);
    gl->glGetIntegerv(GL_MAJOR_VERSION, &major);
    if (!version || major < 3) {
        fspi_render_diag(diag, "OpenGL", "version %s: need 3.0 or later", version ? version : "?");
        goto fail;
    }
    gl->glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
    gl->glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
    if (w > max_rb || h > max_rb) {
        fspi_render_diag(diag, "size", "%dx%d exceeds the driver's %d", w, h, (int)max_rb);
        fsp_renderer_destroy(r);
        return FSP_E_RANGE;
    }
    r->samples = samples > max_samples ? (int)max_samples : samples;
    snprintf(r->info, sizeof r->info, "OpenGL %s, %s, %dx MSAA", version,
             (const char *)gl->glGetString(GL_RENDERER), r->samples);

    {
        const char *ver = r->core ? "#version 330 core\n" : "#version 130\n";
        /* The plain variant now, so a shader problem shows at creation; the others when
         * first drawn with (each costs a compile at start-up otherwise). */
        if (skin_prog_get(r, 0, diag))
            goto fail;
        r->flat = link_program(ver, "", flat_vs_src, flat_fs_src, diag);
        if (!r->flat)
            goto fail;
    }
    fmt = color_format(r->kind);
    gl->glGenFramebuffers(1, &r->ms_fbo);
    gl->glGenRenderbuffers(1, &r->ms_color);
    gl->glGenRenderbuffers(1, &r->ms_depth);
    gl->glBindFramebuffer(GL_FRAMEBUFFER, r->ms_fbo);
    gl->glBindRenderbuffer(GL_RENDERBUFFER, r->ms_color);
    gl->glRenderbufferStorageMultisample(GL_RENDERBUFFER, r->samples > 1 ? r->samples : 0, fmt, w,
                                         h);
    gl->glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                                  r->ms_color);
    gl->glBindRenderbuffer(GL_RENDERBUFFER, r->ms_depth);
    gl->glRenderbufferStorageMultisample(GL_RENDERBUFFER, r->samples > 1 ? r->samples : 0,
                                     GL_DEPTH_COMPONENT24, w, h);
    gl->glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                                  r->ms_depth);
    if (check_fbo("multisample framebuffer", diag))
        goto fail;
    gl->glGenFramebuffers(1, &r->res_fbo);
    gl->glGenRenderbuffers(1, &r->res_color);
    gl->glBindFramebuffer(GL_FRAMEBUFFER, r->res_fbo);
    gl->glBindRenderbuffer(GL_RENDERBUFFER, r->res_color);
    gl->glRenderbufferStorage(GL_RENDERBUFFER, fmt, w, h);
    gl->glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                                  r->res_color);
    if (check_fbo("resolve framebuffer", diag))
        goto fail;
    if (r->kind == FSP_PIXEL_F32) {
        gl->glGenFramebuffers(1, &r->z_fbo);
        gl->glGenRenderbuffers(1, &r->z_color);
        gl->glGenRenderbuffers(1, &r->z_depth);
        gl->glBindFramebuffer(GL_FRAMEBUFFER, r->z_fbo);
        gl->glBindRenderbuffer(GL_RENDERBUFFER, r->z_color);
        gl->glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA32F, w, h);
        gl->glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                                      r->z_color);
        gl->glBindRenderbuffer(GL_RENDERBUFFER, r->z_depth);
        gl->glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);
        gl->glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                                      r->z_depth);
        if (check_fbo("depth framebuffer", diag))
            goto fail;
    }
    gl->glGenVertexArrays(1, &r->vao);
    gl->glGenBuffers(4, r->vbo);
    gl->glGenBuffers(1, &r->ibo);
    gl->glGenVertexArrays(1, &r->net_vao);
    gl->glGenBuffers(1, &r->net_vbo);
    gl->glGenTextures(1, &r->tex_skin);
    gl->glGenTextures(1, &r->tex_trim);
    gl->glGenTextures(1, &r->tex_scan);
    gl->glBindTexture(GL_TEXTURE_2D, r->tex_trim);
    gl->glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    gl->glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    gl->glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl->glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    r->trim_img = malloc((size_t)FSP_RENDER_TRIM_SIZE * FSP_RENDER_TRIM_SIZE);
    if (!r->trim_img) {
        fspi_render_diag(diag, "renderer", "out of memory");
        fsp_renderer_destroy(r);
        return FSP_E_NOMEM;
    }
    gl->glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl->glPixelStorei(GL_PACK_ALIGNMENT, 1);
    if (gl->glGetError() != GL_NO_ERROR) {
        fspi_render_diag(diag, "OpenGL", "set-up failed");
        goto fail;
    }
    *out = r;
    return FSP_OK;
fail:
    fsp_renderer_destroy(r);
    return FSP_E_UNSUPPORTED;
}

void fsp_renderer_destroy(fsp_renderer *r)
{
    if (!r)
        return;
    if (r->ctx) {
        make_current(r);
        gl->glDeleteFramebuffers(1, &r->ms_fbo);
        gl->glDeleteFramebuffers(1, &r->res_fbo);
        gl->glDeleteFramebuffers(1, &r->z_fbo);
        gl->glDeleteRenderbuffers(1, &r->ms_color);
        gl->glDeleteRenderbuffers(1, &r->ms_depth);
        gl->glDeleteRenderbuffers(1, &r->res_color);
        gl->glDeleteRenderbuffers(1, &r->z_color);
        gl->glDeleteRenderbuffers(1, &r->z_depth);
        gl->glDeleteBuffers(4, r->vbo);
        gl->glDeleteBuffers(1, &r->ibo);
        gl->glDeleteBuffers(1, &r->net_vbo);
        gl->glDeleteVertexArrays(1, &r->vao);
        gl->glDeleteVertexArrays(1, &r->net_vao);
        gl->glDeleteTextures(1, &r->tex_skin);
        gl->glDeleteTextures(1, &r->tex_trim);
        gl->glDeleteTextures(1, &r->tex_scan);
        {
            int k;
            for (k = 0; k < 4; k++)
                if (r->skin[k].p)
                    gl->glDeleteProgram(r->skin[k].p);
        }
        if (r->flat)
            gl->glDeleteProgram(r->flat);
        gl->OSMesaMakeCurrent(NULL, NULL, 0, 0, 0);
        gl->OSMesaDestroyContext(r->ctx);
    }
    free(r->plan_mem);
    free(r->trim_img);
    free(r->pos);
    free(r->nrm);
    free(r->tex);
    free(r->uw);
    free(r->idx);
    free(r);
}

const char *fsp_renderer_info(const fsp_renderer *r)
{
    return r->info;
}

int fsp_renderer_is_core(const fsp_renderer *r)
{
    return r->core;
}

int fsp_renderer_samples(const fsp_renderer *r)
{
    return r->samples;
}

void fsp_renderer_set_texture(fsp_renderer *r, const unsigned char *rgba, int width, int height)
{
    r->has_texture = rgba != NULL && width > 0 && height > 0;
    if (!r->has_texture)
        return;
    make_current(r);
    gl->glBindTexture(GL_TEXTURE_2D, r->tex_skin);
    gl->glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    gl->glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    gl->glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl->glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    /* Row 0 of the image is uploaded first, so t = 0 samples the top row. */
    gl->glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
    gl->glGenerateMipmap(GL_TEXTURE_2D);
}

/* The core's plan for nu x nw, made again only when the grid changes. 0, or -1 out of
 * memory. */
static int prepare_plan(fsp_renderer *r, int nu, int nw)
{
    size_t size = fsp_tess_plan_size(nu, nw);
    int pu = 0, pw = 0;
    if (r->plan)
        fsp_tess_plan_grid(r->plan, &pu, &pw);
    if (r->plan && pu == nu && pw == nw)
        return 0;
    r->plan = NULL;
    if (size > r->plan_cap) {
        void *m = realloc(r->plan_mem, size);
        if (!m)
            return -1;
        r->plan_mem = m;
        r->plan_cap = size;
    }
    return fsp_tess_plan_init(&r->plan, nu, nw, r->plan_mem, size) == FSP_OK ? 0 : -1;
}

static int grow(fsp_renderer *r, int nv, int ni)
{
    if (nv > r->tess_cap_v) {
        float *p = realloc(r->pos, (size_t)nv * 3 * sizeof *p);
        float *n = p ? realloc(r->nrm, (size_t)nv * 3 * sizeof *n) : NULL;
        float *t = n ? realloc(r->tex, (size_t)nv * 2 * sizeof *t) : NULL;
        float *u = t ? realloc(r->uw, (size_t)nv * 2 * sizeof *u) : NULL;
        if (p) r->pos = p;
        if (n) r->nrm = n;
        if (t) r->tex = t;
        if (!u)
            return -1;
        r->uw = u;
        r->tess_cap_v = nv;
    }
    if (ni > r->tess_cap_i) {
        uint32_t *i = realloc(r->idx, (size_t)ni * sizeof *i);
        if (!i)
            return -1;
        r->idx = i;
        r->tess_cap_i = ni;
    }
    return 0;
}

static void upload(GLuint vbo, GLuint loc, int comps, const float *data, int n)
{
    gl->glBindBuffer(GL_ARRAY_BUFFER, vbo);
    gl->glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)((size_t)n * (size_t)comps * sizeof(float)), data,
                 GL_STREAM_DRAW);
    gl->glEnableVertexAttribArray(loc);
    gl->glVertexAttribPointer(loc, comps, GL_FLOAT, GL_FALSE, 0, NULL);
}

/* The scan as triangles: a cell with four valid corners gives two, with three gives one.
 * Normals are the area-weighted sums of the faces around each sample. */
static int scan_mesh(fsp_renderer *r, const fsp_scan *s, int *ntri)
{
    int rows = s->rows, cols = s->cols, i, j, n = 0, k;
    if (grow(r, rows * cols, 6 * (rows - 1 > 0 ? rows - 1 : 0) * (cols - 1 > 0 ? cols - 1 : 0) + 6))
        return -1;
    for (i = 0; i < rows * cols; i++)
        for (k = 0; k < 3; k++) {
            r->pos[3 * i + k] = (float)s->xyz[i][k];
            r->nrm[3 * i + k] = 0.0f;
        }
    /* (s, t) at the sample's texel of the scan's colour texture (scan_upload_colors). */
    for (i = 0; i < rows; i++)
        for (j = 0; j < cols; j++) {
            r->tex[2 * (i * cols + j)] = ((float)j + 0.5f) / (float)cols;
            r->tex[2 * (i * cols + j) + 1] = ((float)i + 0.5f) / (float)rows;
        }
    memset(r->uw, 0, (size_t)rows * (size_t)cols * 2 * sizeof(float));
    for (i = 0; i + 1 < rows; i++)
        for (j = 0; j + 1 < cols; j++) {
            uint32_t a = (uint32_t)(i * cols + j), b = a + 1, c = a + (uint32_t)cols, d = c + 1;
            uint32_t tri[2][3];
            int m = 0, t;
            int va = s->valid[a], vb = s->valid[b], vc = s->valid[c], vd = s->valid[d];
            if (va && vb && vc && vd) {
                tri[0][0] = a; tri[0][1] = c; tri[0][2] = b;
                tri[1][0] = b; tri[1][1] = c; tri[1][2] = d;
                m = 2;
            } else if (va && vb && vc) {
                tri[0][0] = a; tri[0][1] = c; tri[0][2] = b;
                m = 1;
            } else if (vb && vc && vd) {
                tri[0][0] = b; tri[0][1] = c; tri[0][2] = d;
                m = 1;
            } else if (va && vc && vd) {
                tri[0][0] = a; tri[0][1] = c; tri[0][2] = d;
                m = 1;
            } else if (va && vb && vd) {
                tri[0][0] = a; tri[0][1] = d; tri[0][2] = b;
                m = 1;
            }
            for (t = 0; t < m; t++) {
                const float *p0 = r->pos + 3 * tri[t][0], *p1 = r->pos + 3 * tri[t][1],
                            *p2 = r->pos + 3 * tri[t][2];
                float e1[3], e2[3], fn[3];
                int q;
                for (q = 0; q < 3; q++) {
                    e1[q] = p1[q] - p0[q];
                    e2[q] = p2[q] - p0[q];
                }
                fn[0] = e1[1] * e2[2] - e1[2] * e2[1];
                fn[1] = e1[2] * e2[0] - e1[0] * e2[2];
                fn[2] = e1[0] * e2[1] - e1[1] * e2[0];
                for (q = 0; q < 3; q++) {
                    r->nrm[3 * tri[t][0] + (uint32_t)q] += fn[q];
                    r->nrm[3 * tri[t][1] + (uint32_t)q] += fn[q];
                    r->nrm[3 * tri[t][2] + (uint32_t)q] += fn[q];
                }
                memcpy(r->idx + 3 * n, tri[t], sizeof tri[t]);
                n++;
            }
        }
    *ntri = n;
    return 0;
}

/* The scan's colours as an RGBA8 texture of one texel per sample (row 0 first). 0, or -1
 * out of memory. */
static int scan_upload_colors(fsp_renderer *r, const fsp_scan *s)
{
    size_t n = (size_t)s->rows * (size_t)s->cols, i;
    unsigned char *img = malloc(4 * n);
    int k;
    if (!img)
        return -1;
    for (i = 0; i < n; i++) {
        for (k = 0; k < 3; k++) {
            float v = s->rgb[i][k];
            v = v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f; /* also NaN to 0 */
            img[4 * i + (size_t)k] = (unsigned char)(v * 255.0f + 0.5f);
        }
        img[4 * i + 3] = 255;
    }
    gl->glBindTexture(GL_TEXTURE_2D, r->tex_scan);
    gl->glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    gl->glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    gl->glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl->glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    gl->glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, s->cols, s->rows, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                     img);
    free(img);
    return 0;
}

/* The control net as screen-space quads (lines) and squares (points), in NDC; the colour
 * rides in the normal attribute of the flat program. */
static int net_mesh(fsp_renderer *r, const fsp_mask *m, float *buf, int cap)
{
    fsp_real ndc[FSP_MASK_ROWS][FSP_MASK_COLS][3];
    fsp_real lw = 1.2 * (r->height < r->width ? r->height : r->width) / 512.0;
    fsp_real ps = 2.2 * lw;
    int i, j, n = 0, dir;
    static const float line_col[3] = { 0.10f, 0.16f, 0.42f }, pt_col[3] = { 0.80f, 0.08f, 0.06f };
    if (lw < 1.0)
        lw = 1.0;
    for (i = 0; i < FSP_MASK_ROWS; i++)
        for (j = 0; j < FSP_MASK_COLS; j++)
            fspi_render_project(r->view, r->proj, m->cp[i][j], ndc[i][j]);
#define NET_VERT(X, Y, C)                                                          \
    do {                                                                           \
        if (n + 6 <= cap) {                                                        \
            buf[n++] = (float)(X); buf[n++] = (float)(Y); buf[n++] = 0.0f;         \
            buf[n++] = (C)[0]; buf[n++] = (C)[1]; buf[n++] = (C)[2];               \
        }                                                                          \
    } while (0)
    for (dir = 0; dir < 2; dir++)
        for (i = 0; i < FSP_MASK_ROWS; i++)
            for (j = 0; j < FSP_MASK_COLS; j++) {
                int i2 = dir ? i + 1 : i, j2 = dir ? j : j + 1;
                fsp_real ax, ay, bx, by, dx, dy, l, ox, oy;
                if (i2 >= FSP_MASK_ROWS || j2 >= FSP_MASK_COLS)
                    continue;
                ax = ndc[i][j][0] * r->width / 2; ay = ndc[i][j][1] * r->height / 2;
                bx = ndc[i2][j2][0] * r->width / 2; by = ndc[i2][j2][1] * r->height / 2;
                dx = bx - ax; dy = by - ay;
                l = sqrt(dx * dx + dy * dy);
                if (l <= 0)
                    continue;
                ox = -dy / l * lw / 2 * 2 / r->width;
                oy = dx / l * lw / 2 * 2 / r->height;
                NET_VERT(ndc[i][j][0] + ox, ndc[i][j][1] + oy, line_col);
                NET_VERT(ndc[i][j][0] - ox, ndc[i][j][1] - oy, line_col);
                NET_VERT(ndc[i2][j2][0] + ox, ndc[i2][j2][1] + oy, line_col);
                NET_VERT(ndc[i2][j2][0] + ox, ndc[i2][j2][1] + oy, line_col);
                NET_VERT(ndc[i][j][0] - ox, ndc[i][j][1] - oy, line_col);
                NET_VERT(ndc[i2][j2][0] - ox, ndc[i2][j2][1] - oy, line_col);
            }
    for (i = 0; i < FSP_MASK_ROWS; i++)
        for (j = 0; j < FSP_MASK_COLS; j++) {
            fsp_real hx = ps / r->width, hy = ps / r->height, x = ndc[i][j][0], y = ndc[i][j][1];
            NET_VERT(x - hx, y - hy, pt_col);
            NET_VERT(x + hx, y - hy, pt_col);
            NET_VERT(x + hx, y + hy, pt_col);
            NET_VERT(x - hx, y - hy, pt_col);
            NET_VERT(x + hx, y + hy, pt_col);
            NET_VERT(x - hx, y + hy, pt_col);
        }
#undef NET_VERT
    return n / 6;
}

/* Draws triangles [first, first + count) of the bound index buffer with skin program
 * `trim` (1: with the hole test). */
static int draw_geometry(fsp_renderer *r, const fsp_scene *sc, int first, int count, int trim,
                         int mode, int scan_tex, fsp_diag *diag)
{
    static const float fill[3] = { 0.78f, 0.05f, 0.62f };
    float key[3] = { -0.42f, 0.52f, 0.74f };
    int variant = trim + 2 * (scan_tex || (sc->textured && r->has_texture));
    const struct skin_prog *sp = &r->skin[variant];
    float kn[3], fn[3], l1 = 0, l2 = 0, a[3];
    int k;
    if (count <= 0)
        return 0;
    if (skin_prog_get(r, variant, diag))
        return -1;
    if (sc->lambert) {
        if (sc->light[0] == 0 && sc->light[1] == 0 && sc->light[2] == 0) {
            key[0] = 0.0f;
            key[1] = 0.64278761f; /* sin 40 degrees */
            key[2] = 0.76604444f;
        } else {
            for (k = 0; k < 3; k++)
                key[k] = (float)sc->light[k];
        }
    }
    for (k = 0; k < 3; k++) {
        l1 += key[k] * key[k];
        l2 += fill[k] * fill[k];
    }
    if (!(l1 > 0))
        l1 = 1;
    for (k = 0; k < 3; k++) {
        kn[k] = key[k] / sqrtf(l1);
        fn[k] = fill[k] / sqrtf(l2);
    }
    if (sc->skin[0] == 0 && sc->skin[1] == 0 && sc->skin[2] == 0) {
        a[0] = 0.87f;
        a[1] = 0.67f;
        a[2] = 0.56f;
    } else {
        memcpy(a, sc->skin, sizeof a);
    }
    gl->glUseProgram(sp->p);
    gl->glUniformMatrix4fv(sp->view, 1, GL_FALSE, r->view);
    gl->glUniformMatrix4fv(sp->proj, 1, GL_FALSE, r->proj);
    gl->glUniform1i(sp->mode, mode);
    gl->glUniform1i(sp->lambert, sc->lambert != 0);
    gl->glUniform3fv(sp->key, 1, kn);
    gl->glUniform3fv(sp->fill, 1, fn);
    gl->glUniform1i(sp->tex, 0);
    gl->glUniform1i(sp->trim, 1);
    gl->glUniform3fv(sp->albedo, 1, a);
    gl->glActiveTexture(GL_TEXTURE0);
    gl->glBindTexture(GL_TEXTURE_2D, scan_tex ? r->tex_scan : r->tex_skin);
    gl->glActiveTexture(GL_TEXTURE1);
    gl->glBindTexture(GL_TEXTURE_2D, r->tex_trim);
    gl->glActiveTexture(GL_TEXTURE0);
    gl->glBindVertexArray(r->vao);
    /* In batches, each flushed: llvmpipe bins a call's triangles in memory before any is
     * rasterised, and a scan's grid of 256 x 256 samples in one call takes 70 MB of fresh
     * pages (18 000 page faults, 0.2 s of CPU on a guest where a fault costs 10 us) where
     * batches of 8192 reuse the same few MB. The same triangles in the same order give the
     * same pixels (GL's invariance; test_render compares the two). */
    {
        int done, batch = r->batch > 0 ? r->batch : FSPI_RENDER_BATCH;
        for (done = 0; done < count; done += batch) {
            int n = count - done < batch ? count - done : batch;
            gl->glDrawElements(GL_TRIANGLES, 3 * n, GL_UNSIGNED_INT,
                           (const void *)((size_t)(first + done) * 3 * sizeof(uint32_t)));
            if (done + n < count)
                gl->glFlush();
        }
    }
    return 0;
}

/* The mask's triangles: all of them without holes; with holes, the cells away from every
 * hole plainly, the cells across a hole's edge with the hole test, and none inside. */
static int draw_mask(fsp_renderer *r, const fsp_scene *sc, int holes, int mode, fsp_diag *diag)
{
    if (!holes)
        return draw_geometry(r, sc, 0, r->n_plain + r->n_edge + r->n_inside, 0, mode, 0, diag);
    if (draw_geometry(r, sc, 0, r->n_plain, 0, mode, 0, diag))
        return -1;
    return draw_geometry(r, sc, r->n_plain, r->n_edge, 1, mode, 0, diag);
}

/* Sorts the cells of the nu x nw grid by what the hole texture holds over them (with one
 * texel of margin for its bilinear filter): plain, edge, inside; writes their triangles in
 * that order. */
static void sort_cells(fsp_renderer *r, int nu, int nw, int holes)
{
    int i, j, T = FSP_RENDER_TRIM_SIZE, pass, n = 0;
    r->n_plain = r->n_edge = r->n_inside = 0;
    for (pass = 0; pass < 3; pass++)
        for (i = 0; i + 1 < nu; i++)
            for (j = 0; j + 1 < nw; j++) {
                int kind = 0;
                if (holes) {
                    int y0 = (int)floor((double)i / (nu - 1) * T) - 1;
                    int y1 = (int)ceil((double)(i + 1) / (nu - 1) * T) + 1;
                    int x0 = (int)floor((double)j / (nw - 1) * T) - 1;
                    int x1 = (int)ceil((double)(j + 1) / (nw - 1) * T) + 1;
                    int y, x, lo = 255, hi = 0;
                    y0 = y0 < 0 ? 0 : y0;
                    x0 = x0 < 0 ? 0 : x0;
                    y1 = y1 > T ? T : y1;
                    x1 = x1 > T ? T : x1;
                    for (y = y0; y < y1; y++)
                        for (x = x0; x < x1; x++) {
                            int v = r->trim_img[(size_t)y * (size_t)T + (size_t)x];
                            lo = v < lo ? v : lo;
                            hi = v > hi ? v : hi;
                        }
                    kind = lo == 255 ? 0 : hi == 0 ? 2 : 1;
                }
                if (kind != pass)
                    continue;
                {
                    uint32_t a = (uint32_t)(i * nw + j), b = a + (uint32_t)nw, c = a + 1,
                             d = b + 1;
                    uint32_t *o = r->idx + 6 * (size_t)n;
                    o[0] = a; o[1] = b; o[2] = c;
                    o[3] = b; o[4] = d; o[5] = c;
                    n++;
                }
                if (pass == 0)
                    r->n_plain += 2;
                else if (pass == 1)
                    r->n_edge += 2;
                else
                    r->n_inside += 2;
            }
}

fsp_result fsp_renderer_draw(fsp_renderer *r, const fsp_scene *sc, fsp_render_times *times,
                             fsp_diag *diag)
{
    double t0 = now(), t1;
    fsp_real zn, zf;
    int mask_tris = 0, want_mask = sc->mask && !sc->scan_only, nverts = 0, i, holes = 0;
    GLenum err;

    make_current(r);
    if (!(sc->camera.radius > 0) || !isfinite(sc->camera.radius)) {
        fspi_render_diag(diag, "camera", "zero or non-finite radius");
        return FSP_E_DEGENERATE;
    }
    fspi_render_camera_matrices(&sc->camera, r->width, r->height, r->view, r->proj, &zn, &zf);
    memcpy(r->background, sc->background, sizeof r->background);
    if (want_mask) {
        fsp_tess_buffers t;
        int nu = sc->nu ? sc->nu : FSP_TESS_DEFAULT_NU, nw = sc->nw ? sc->nw : FSP_TESS_DEFAULT_NW;
        if (nu < 2 || nw < 2 || nu > FSP_TESS_MAX || nw > FSP_TESS_MAX) {
            fspi_render_diag(diag, "tessellation", "%dx%d is outside 2..%d", nu, nw, FSP_TESS_MAX);
            return FSP_E_RANGE;
        }
        nverts = fsp_tess_vertex_count(nu, nw);
        if (grow(r, nverts, fsp_tess_index_count(nu, nw))) {
            fspi_render_diag(diag, "tessellation", "out of memory");
            return FSP_E_NOMEM;
        }
        if (prepare_plan(r, nu, nw)) {
            fspi_render_diag(diag, "tessellation", "out of memory");
            return FSP_E_NOMEM;
        }
        memset(&t, 0, sizeof t);
        t.positions = r->pos;
        t.normals = r->nrm;
        t.texcoords = r->tex;
        t.params = r->uw;
        if (fsp_tess_run(r->plan, sc->mask, &t) != FSP_OK) {
            fspi_render_diag(diag, "mask", "a tessellated vertex is not finite");
            return FSP_E_NOT_FINITE;
        }
        mask_tris = 2 * (nu - 1) * (nw - 1);
        holes = !sc->no_holes && sc->mask->ntrims > 0;
        if (holes && (!r->trims_valid || r->ntrims != sc->mask->ntrims ||
                      memcmp(r->trims, sc->mask->trims,
                             (size_t)r->ntrims * sizeof r->trims[0]) != 0)) {
            fsp_render_trim_raster(r->trim_img, FSP_RENDER_TRIM_SIZE, sc->mask);
            gl->glBindTexture(GL_TEXTURE_2D, r->tex_trim);
            gl->glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, FSP_RENDER_TRIM_SIZE, FSP_RENDER_TRIM_SIZE, 0,
                         GL_RED, GL_UNSIGNED_BYTE, r->trim_img);
            r->ntrims = sc->mask->ntrims;
            memcpy(r->trims, sc->mask->trims, (size_t)r->ntrims * sizeof r->trims[0]);
            r->trims_valid = 1;
            r->ibo_nu = 0; /* the cells must be sorted again */
        }
        if (r->ibo_nu != nu || r->ibo_nw != nw || r->ibo_holes != holes) {
            sort_cells(r, nu, nw, holes);
            gl->glBindVertexArray(r->vao);
            gl->glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, r->ibo);
            gl->glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                         (GLsizeiptr)((size_t)mask_tris * 3 * sizeof(uint32_t)), r->idx,
                         GL_STATIC_DRAW);
            r->ibo_nu = nu;
            r->ibo_nw = nw;
            r->ibo_holes = holes;
        }
        for (i = 0; i < 3 * nverts; i++)
            if (!isfinite(r->pos[i])) {
                fspi_render_diag(diag, "mask", "a tessellated vertex is not finite");
                return FSP_E_NOT_FINITE;
            }
    }
    t1 = now();
    if (times)
        times->tessellate = t1 - t0;

    gl->glBindFramebuffer(GL_FRAMEBUFFER, r->ms_fbo);
    gl->glViewport(0, 0, r->width, r->height);
    gl->glClearColor(sc->background[0], sc->background[1], sc->background[2], sc->background[3]);
    gl->glClearDepth(1.0);
    gl->glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    gl->glEnable(GL_DEPTH_TEST);
    gl->glDepthFunc(GL_LESS);
    gl->glDisable(GL_CULL_FACE);
    gl->glDisable(GL_BLEND);
    /* The projection flips y, which turns the front faces clockwise on screen. */
    gl->glFrontFace(GL_CW);
    if (r->samples > 1)
        gl->glEnable(GL_MULTISAMPLE);

    gl->glBindVertexArray(r->vao);
    if (want_mask) {
        upload(r->vbo[0], A_POS, 3, r->pos, nverts);
        upload(r->vbo[1], A_NRM, 3, r->nrm, nverts);
        upload(r->vbo[2], A_TEX, 2, r->tex, nverts);
        upload(r->vbo[3], A_UW, 2, r->uw, nverts);
        gl->glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, r->ibo);
        if (draw_mask(r, sc, holes, 0, diag))
            return FSP_E_UNSUPPORTED;
        if (r->kind == FSP_PIXEL_F32) {
            gl->glBindFramebuffer(GL_FRAMEBUFFER, r->z_fbo);
            gl->glClearColor(-1.0f, 0.0f, 0.0f, 0.0f);
            gl->glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
            if (draw_mask(r, sc, holes, 1, diag))
                return FSP_E_UNSUPPORTED;
            gl->glBindFramebuffer(GL_FRAMEBUFFER, r->ms_fbo);
        }
    } else if (r->kind == FSP_PIXEL_F32) {
        gl->glBindFramebuffer(GL_FRAMEBUFFER, r->z_fbo);
        gl->glClearColor(-1.0f, 0.0f, 0.0f, 0.0f);
        gl->glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        gl->glBindFramebuffer(GL_FRAMEBUFFER, r->ms_fbo);
    }
    if (sc->scan) {
        int ntri = 0, nv = sc->scan->rows * sc->scan->cols;
        int scan_tex = sc->scan_color && sc->scan->has_color;
        fsp_scene plain = *sc;
        if (scan_mesh(r, sc->scan, &ntri)) {
            fspi_render_diag(diag, "scan", "out of memory");
            return FSP_E_NOMEM;
        }
        upload(r->vbo[0], A_POS, 3, r->pos, nv);
        upload(r->vbo[1], A_NRM, 3, r->nrm, nv);
        upload(r->vbo[2], A_TEX, 2, r->tex, nv);
        upload(r->vbo[3], A_UW, 2, r->uw, nv);
        gl->glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, r->ibo);
        gl->glBufferData(GL_ELEMENT_ARRAY_BUFFER, (GLsizeiptr)((size_t)ntri * 3 * sizeof(uint32_t)),
                     r->idx, GL_STREAM_DRAW);
        r->ibo_nu = r->ibo_nw = 0; /* the mask's triangles must be uploaded again */
        plain.textured = 0;
        plain.no_holes = 1;
        {
            static fsp_mask none; /* no trims: draw_geometry reads ntrims */
            plain.mask = &none;
        }
        if (scan_tex && scan_upload_colors(r, sc->scan)) {
            fspi_render_diag(diag, "scan", "out of memory");
            return FSP_E_NOMEM;
        }
        if (draw_geometry(r, &plain, 0, ntri, 0, 0, scan_tex, diag))
            return FSP_E_UNSUPPORTED;
        if (r->kind == FSP_PIXEL_F32 && !sc->no_depth) {
            gl->glBindFramebuffer(GL_FRAMEBUFFER, r->z_fbo);
            if (draw_geometry(r, &plain, 0, ntri, 0, 1, scan_tex, diag))
                return FSP_E_UNSUPPORTED;
            gl->glBindFramebuffer(GL_FRAMEBUFFER, r->ms_fbo);
        }
    }
    if (sc->net && sc->mask) {
        enum { NET_FLOATS = 6 * 6 * (2 * FSP_MASK_CPS + FSP_MASK_CPS) };
        static float netbuf[NET_FLOATS];
        int nv = net_mesh(r, sc->mask, netbuf, NET_FLOATS);
        gl->glDisable(GL_DEPTH_TEST);
        gl->glUseProgram(r->flat);
        gl->glBindVertexArray(r->net_vao);
        gl->glBindBuffer(GL_ARRAY_BUFFER, r->net_vbo);
        gl->glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)((size_t)nv * 6 * sizeof(float)), netbuf,
                     GL_STREAM_DRAW);
        gl->glEnableVertexAttribArray(A_POS);
        gl->glVertexAttribPointer(A_POS, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), NULL);
        gl->glEnableVertexAttribArray(A_NRM);
        gl->glVertexAttribPointer(A_NRM, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                              (const void *)(3 * sizeof(float)));
        gl->glDrawArrays(GL_TRIANGLES, 0, nv);
        gl->glEnable(GL_DEPTH_TEST);
    }
    gl->glBindFramebuffer(GL_READ_FRAMEBUFFER, r->ms_fbo);
    gl->glBindFramebuffer(GL_DRAW_FRAMEBUFFER, r->res_fbo);
    gl->glBlitFramebuffer(0, 0, r->width, r->height, 0, 0, r->width, r->height, GL_COLOR_BUFFER_BIT,
                      GL_NEAREST);
    gl->glFinish();
    err = gl->glGetError();
    if (times)
        times->draw = now() - t1;
    if (err != GL_NO_ERROR) {
        fspi_render_diag(diag, "OpenGL", "error 0x%x while drawing", (unsigned)err);
        return FSP_E_UNSUPPORTED;
    }
    (void)zn;
    (void)zf;
    return FSP_OK;
}

size_t fsp_image_bytes(int width, int height, fsp_pixel_kind kind)
{
    size_t per = kind == FSP_PIXEL_U8 ? 1 : kind == FSP_PIXEL_U16 ? 2 : 4;
    return (size_t)width * (size_t)height * 4 * per;
}

fsp_result fsp_renderer_read(fsp_renderer *r, fsp_image *img, fsp_render_times *times)
{
    double t0 = now();
    size_t n = (size_t)r->width * (size_t)r->height, i;
    int transparent = r->background[0] == 0 && r->background[1] == 0 &&
                      r->background[2] == 0 && r->background[3] == 0;
    if (img->width != r->width || img->height != r->height || img->kind != r->kind)
        return FSP_E_RANGE;
    make_current(r);
    gl->glBindFramebuffer(GL_READ_FRAMEBUFFER, r->res_fbo);
    gl->glReadBuffer(GL_COLOR_ATTACHMENT0);
    if (r->kind == FSP_PIXEL_U8) {
        unsigned char *p = img->rgba;
        gl->glReadPixels(0, 0, r->width, r->height, GL_RGBA, GL_UNSIGNED_BYTE, p);
        if (transparent)
            for (i = 0; i < n; i++, p += 4)
                if (p[3] > 0 && p[3] < 255) {
                    int k;
                    for (k = 0; k < 3; k++) {
                        unsigned v = (p[k] * 255u + p[3] / 2u) / p[3];
                        p[k] = (unsigned char)(v > 255 ? 255 : v);
                    }
                }
    } else if (r->kind == FSP_PIXEL_U16) {
        uint16_t *p = img->rgba;
        gl->glReadPixels(0, 0, r->width, r->height, GL_RGBA, GL_UNSIGNED_SHORT, p);
        if (transparent)
            for (i = 0; i < n; i++, p += 4)
                if (p[3] > 0 && p[3] < 65535) {
                    int k;
                    for (k = 0; k < 3; k++) {
                        unsigned long v = (p[k] * 65535ul + p[3] / 2u) / p[3];
                        p[k] = (uint16_t)(v > 65535 ? 65535 : v);
                    }
                }
    } else {
        gl->glReadPixels(0, 0, r->width, r->height, GL_RGBA, GL_FLOAT, img->rgba);
        if (img->z) {
            float *tmp = malloc(n * 4 * sizeof *tmp);
            if (!tmp)
                return FSP_E_NOMEM;
            gl->glBindFramebuffer(GL_READ_FRAMEBUFFER, r->z_fbo);
            gl->glReadPixels(0, 0, r->width, r->height, GL_RGBA, GL_FLOAT, tmp);
            for (i = 0; i < n; i++)
                img->z[i] = tmp[4 * i] < 0.0f ? (float)HUGE_VAL : tmp[4 * i];
            free(tmp);
        }
    }
    if (times)
        times->read = now() - t0;
    return gl->glGetError() == GL_NO_ERROR ? FSP_OK : FSP_E_UNSUPPORTED;
}
