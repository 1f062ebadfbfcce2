/* examples/engine.c — what a game engine does with libfacespline every frame: the mask and
 * the AU table arrive as bytes (from the engine's asset system; here read from files, or
 * the library's built-in table), a sequence drives the AU weights, and each frame poses
 * the mask and tessellates it into the vertex buffer the engine uploads as it is
 * (x y z, nx ny nz, s t floats per vertex; the index buffer is written once).
 *
 *     cc examples/engine.c $(pkg-config --cflags --libs facespline) -o engine
 *     ./engine MASK.fsm [TABLE.fau]
 *
 * It prints the buffer sizes and the median time per frame of posing and tessellating. */
#define _POSIX_C_SOURCE 200809L /* clock_gettime, for the timing only */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <facespline.h>

/* The animation, as an asset would hold it: two seconds through three expressions. */
static const char sequence[] = "facespline-seq 1\n"
                               "fps 30\n"
                               "key 0 neutral\n"
                               "key 0.5 happiness smooth\n"
                               "key 1 surprise smooth\n"
                               "key 1.5 au 12L=1,45=0.5\n"
                               "key 2 neutral\n";

/* The engine's side: bytes of a file. The library itself never touches files. */
static char *read_all(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    char *buf = NULL;
    size_t cap = 0, n = 0, got;
    if (!f)
        return NULL;
    do {
        if (n == cap) {
            char *nb = realloc(buf, cap = cap ? 2 * cap : 65536);
            if (!nb) {
                free(buf);
                fclose(f);
                return NULL;
            }
            buf = nb;
        }
        got = fread(buf + n, 1, cap - n, f);
        n += got;
    } while (got > 0);
    fclose(f);
    *len = n;
    return buf;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static int fail(const char *what, fsp_result r, const fsp_diag *d)
{
    if (d)
        fprintf(stderr, "engine: %s:%d: %s: %s (%s)\n", what, d->line, d->field, d->message,
                fsp_result_string(r));
    else
        fprintf(stderr, "engine: %s: %s\n", what, fsp_result_string(r));
    return 1;
}

int main(int argc, char **argv)
{
    static fsp_mask neutral, posed; /* static: a mask is about 25 KB */
    static fsp_au_table table;      /* about 240 KB */
    static fsp_seq seq;             /* about 70 KB */
    enum { FRAMES = 300 };
    double t[FRAMES];
    fsp_tess_plan *plan;
    fsp_tess_buffers out;
    fsp_au_weights w;
    fsp_diag d;
    fsp_result r;
    char *buf;
    size_t len, plan_size;
    void *plan_mem;
    float *vertices;
    uint32_t *indices;
    int nu, nw, nv, ntri, f, nframes;

    if (argc < 2 || argc > 3) {
        fprintf(stderr, "usage: engine MASK.fsm [TABLE.fau]\n");
        return 2;
    }
    /* Load: the mask, and the AU table (the engine's file, or the built-in text). */
    if (!(buf = read_all(argv[1], &len))) {
        fprintf(stderr, "engine: %s: cannot read\n", argv[1]);
        return 1;
    }
    r = fsp_mask_read(&neutral, buf, len, &d);
    free(buf);
    if (r != FSP_OK)
        return fail(argv[1], r, &d);
    if (argc == 3) {
        if (!(buf = read_all(argv[2], &len))) {
            fprintf(stderr, "engine: %s: cannot read\n", argv[2]);
            return 1;
        }
        r = fsp_au_table_read(&table, buf, len, &d);
        free(buf);
        if (r != FSP_OK)
            return fail(argv[2], r, &d);
    } else {
        const char *text = fsp_au_default_text(&len);
        if ((r = fsp_au_table_read(&table, text, len, &d)) != FSP_OK)
            return fail("built-in table", r, &d);
    }
    if ((r = fsp_seq_read(&seq, sequence, sizeof sequence - 1, &table, &d)) != FSP_OK)
        return fail("sequence", r, &d);
    nframes = fsp_seq_frame_count(&seq);

    /* Once: the tessellation plan (caller memory), the vertex and index buffers. */
    plan_size = fsp_tess_plan_size(0, 0);
    plan_mem = malloc(plan_size);
    if (!plan_mem || (r = fsp_tess_plan_init(&plan, 0, 0, plan_mem, plan_size)) != FSP_OK)
        return fail("plan", plan_mem ? r : FSP_E_NOMEM, NULL);
    fsp_tess_plan_grid(plan, &nu, &nw);
    nv = fsp_tess_vertex_count(nu, nw);
    vertices = malloc((size_t)nv * FSP_TESS_VERTEX_FLOATS * sizeof(float));
    indices = malloc((size_t)fsp_tess_index_count(nu, nw) * sizeof(uint32_t));
    if (!vertices || !indices)
        return fail("buffers", FSP_E_NOMEM, NULL);
    ntri = fsp_tess_indices(indices, nu, nw);
    memset(&out, 0, sizeof out);
    out.vertices = vertices;

    /* Every frame: weights from the sequence, pose, tessellate (then the engine would
     * upload `vertices`). */
    for (f = 0; f < FRAMES; f++) {
        double t0 = now();
        fsp_seq_sample(&w, &seq, f % nframes);
        if ((r = fsp_facs_pose(&posed, &neutral, &table, &w)) != FSP_OK)
            return fail("pose", r, NULL);
        if ((r = fsp_tess_run(plan, &posed, &out)) != FSP_OK)
            return fail("tessellate", r, NULL);
        t[f] = now() - t0;
    }
    qsort(t, FRAMES, sizeof t[0], cmp_double);
    printf("engine: %d frames of %d vertices (%d x %d), %d triangles, %zu bytes of vertices a "
           "frame; pose + tessellate %.1f us a frame (median)\n",
           FRAMES, nv, nu, nw, ntri, (size_t)nv * FSP_TESS_VERTEX_FLOATS * sizeof(float),
           1e6 * t[FRAMES / 2]);
    free(vertices);
    free(indices);
    free(plan_mem);
    return 0;
}
