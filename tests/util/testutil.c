/* tests/util/testutil.c — shared test helpers. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "testutil.h"

void test_assert_near(double got, double want, double tol, const char *expr, const char *file,
                      int line)
{
    if (!(fabs(got - want) <= tol)) {
        print_error("%s = %.17g, want %.17g (difference %.3g > tolerance %.3g)\n", expr, got,
                    want, fabs(got - want), tol);
        _fail(file, line);
    }
}

void test_assert_field_once(const fsp_diag *diag, const char *file, int line)
{
    size_t n = strlen(diag->field);
    if (n > 0 && strncmp(diag->message, diag->field, n) == 0 && diag->message[n] == ':') {
        print_error("field '%s' named again in the message: '%s'\n", diag->field, diag->message);
        _fail(file, line);
    }
}

void test_assert_result(fsp_result got, fsp_result want, const fsp_diag *diag, const char *expr,
                        const char *file, int line)
{
    if (got != want) {
        print_error("%s returned %s (%s), want %s\n", expr, fsp_result_name(got),
                    fsp_result_string(got), fsp_result_name(want));
        if (diag)
            print_error("  diag: line %d column %d field '%s': %s\n", diag->line, diag->column,
                        diag->field, diag->message);
        _fail(file, line);
    }
}

void test_poison(void *p, size_t bytes)
{
    memset(p, 0xA5, bytes);
}

void test_poison_reals(double *p, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        p[i] = TEST_POISON;
}

uint64_t test_rng_next(test_rng *r)
{
    return fsp_synth_splitmix64(&r->s);
}

double test_rng_uniform(test_rng *r, double lo, double hi)
{
    return lo + (hi - lo) * ((double)(test_rng_next(r) >> 11) * 0x1.0p-53);
}

double test_rng_normal(test_rng *r)
{
    double u = test_rng_uniform(r, 1e-300, 1.0), v = test_rng_uniform(r, 0.0, 1.0);
    return sqrt(-2.0 * log(u)) * cos(6.283185307179586 * v);
}

char *test_read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    char *buf;
    long n;
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = malloc((size_t)n + 1);
    if (!buf || fread(buf, 1, (size_t)n, f) != (size_t)n) {
        free(buf);
        fclose(f);
        return NULL;
    }
    fclose(f);
    buf[n] = '\0';
    *len = (size_t)n;
    return buf;
}

const char *test_shared_data(void)
{
    static const char *const candidates[] = { "../shared/data", "../../shared/data" };
    struct stat st;
    const char *env = getenv("FSP_SHARED_DATA");
    size_t i;
    /* Set, it is the only place looked at: FSP_SHARED_DATA=/nonexistent hides the data as a
     * fresh CI machine lacks it. */
    if (env && *env)
        return stat(env, &st) == 0 && S_ISDIR(st.st_mode) ? env : NULL;
    for (i = 0; i < sizeof candidates / sizeof candidates[0]; i++)
        if (stat(candidates[i], &st) == 0 && S_ISDIR(st.st_mode))
            return candidates[i];
    return NULL;
}

test_lines test_file_lines;

void test_lines_add(test_lines *l, const char *fmt, ...)
{
    va_list ap;
    assert_true(l->n < TEST_LINES_MAX);
    va_start(ap, fmt);
    vsnprintf(l->s[l->n++], sizeof l->s[0], fmt, ap);
    va_end(ap);
}

void test_lines_set(test_lines *l, int i, const char *text)
{
    assert_true(i < l->n);
    snprintf(l->s[i], sizeof l->s[0], "%s", text);
}

void test_lines_insert(test_lines *l, int at, const char *text)
{
    assert_true(l->n < TEST_LINES_MAX && at <= l->n);
    memmove(l->s[at + 1], l->s[at], sizeof l->s[0] * (size_t)(l->n - at));
    l->n++;
    test_lines_set(l, at, text);
}

void test_lines_delete(test_lines *l, int at)
{
    assert_true(at < l->n);
    memmove(l->s[at], l->s[at + 1], sizeof l->s[0] * (size_t)(l->n - at - 1));
    l->n--;
}

char *test_lines_join(const test_lines *l, const char *eol, size_t *len)
{
    size_t n = 0, k;
    char *buf, *p;
    int i;
    for (i = 0; i < l->n; i++)
        n += strlen(l->s[i]) + strlen(eol);
    buf = malloc(n ? n : 1);
    assert_non_null(buf);
    for (i = 0, p = buf; i < l->n; i++) {
        k = strlen(l->s[i]);
        memcpy(p, l->s[i], k);
        p += k;
        memcpy(p, eol, strlen(eol));
        p += strlen(eol);
    }
    *len = n;
    return buf;
}

char *test_exact_copy(const char *s, size_t len)
{
    char *p = malloc(len ? len : 1);
    assert_non_null(p);
    memcpy(p, s, len);
    return p;
}

void test_scan_alloc(fsp_scan *scan, int rows, int cols)
{
    size_t n = fsp_scan_bytes(rows, cols);
    void *mem = n ? malloc(n) : NULL;
    if (!mem || fsp_scan_init(scan, rows, cols, mem, n) != FSP_OK) {
        fprintf(stderr, "test_scan_alloc: no memory for a %d x %d grid\n", rows, cols);
        exit(2);
    }
}

void test_params_alloc(fsp_params *params, int rows, int cols)
{
    size_t n = fsp_params_bytes(rows, cols);
    void *mem = n ? malloc(n) : NULL;
    if (!mem || fsp_params_init(params, rows, cols, mem, n) != FSP_OK) {
        fprintf(stderr, "test_params_alloc: no memory for a %d x %d grid\n", rows, cols);
        exit(2);
    }
}

void test_plane_mask(fsp_mask *m, int bumpy)
{
    int r, c;
    fsp_mask_init(m);
    for (r = 0; r < 13; r++)
        for (c = 0; c < 16; c++) {
            m->cp[r][c][0] = c - 7.5;  /* x increases with the column */
            m->cp[r][c][1] = 6.0 - r;  /* y decreases with the row */
            m->cp[r][c][2] = bumpy ? 0.4 * sin(0.7 * r) * cos(0.5 * c) : 0.0;
            m->cp[r][c][3] = c / 15.0;
            m->cp[r][c][4] = r / 12.0;
        }
}
