/* tests/util/testutil.h — helpers every cmocka suite shares. */
#ifndef FSP_TESTUTIL_H
#define FSP_TESTUTIL_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "facespline.h"
#include "tool.h"

/* Fails the test, printing both values, when |got - want| > tol (absolute). */
#define assert_near(got, want, tol) \
    test_assert_near((double)(got), (double)(want), (double)(tol), #got, __FILE__, __LINE__)
void test_assert_near(double got, double want, double tol, const char *expr, const char *file,
                      int line);

/* Fails unless r == FSP_OK, printing the result and the diagnostic. */
#define assert_ok(r, diag) test_assert_result((r), FSP_OK, (diag), #r, __FILE__, __LINE__)
#define assert_result(r, want, diag) \
    test_assert_result((r), (want), (diag), #r, __FILE__, __LINE__)
void test_assert_result(fsp_result got, fsp_result want, const fsp_diag *diag, const char *expr,
                        const char *file, int line);

/* Fails when a diagnostic's message begins with its own field: the tools print
 * "PATH:LINE: FIELD: MESSAGE" (tool_report), so the field must be named by diag.field
 * alone, not again at the start of the message. */
#define assert_field_once(diag) test_assert_field_once((diag), __FILE__, __LINE__)
void test_assert_field_once(const fsp_diag *diag, const char *file, int line);

/* A value no computation produces, to fill outputs before a call. */
#define TEST_POISON (-7.77e300)
void test_poison(void *p, size_t bytes);
void test_poison_reals(double *p, size_t n);

/* A small deterministic generator (the core's splitmix64, fsp_synth_splitmix64), so tests
 * do not depend on libc's rand. */
typedef struct test_rng { uint64_t s; } test_rng;
uint64_t test_rng_next(test_rng *r);
double test_rng_uniform(test_rng *r, double lo, double hi);
double test_rng_normal(test_rng *r);

/* Reads a whole file (NULL when absent); caller frees. */
char *test_read_file(const char *path, size_t *len);

/* A writer's output is collected with tools/common's tool_membuf (tool.h). */


/* A text file as lines, for building bad-input tables: add, replace, insert and delete
 * lines, then join them with LF or CRLF. */
#define TEST_LINES_MAX 512
typedef struct test_lines {
    int n;
    char s[TEST_LINES_MAX][320];
} test_lines;
extern test_lines test_file_lines; /* one shared instance (about 160 KB) */
void test_lines_add(test_lines *l, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
void test_lines_set(test_lines *l, int i, const char *text);
void test_lines_insert(test_lines *l, int at, const char *text);
void test_lines_delete(test_lines *l, int at);
/* The lines joined with `eol` after each, in a malloc'd buffer of exactly *len bytes (no
 * NUL after it, so an over-read is caught by AddressSanitizer). */
char *test_lines_join(const test_lines *l, const char *eol, size_t *len);

/* A malloc'd copy of s[0..len) of exactly len bytes (never NULL). */
char *test_exact_copy(const char *s, size_t len);

/* Gives `scan` (or `params`) heap memory for rows x cols samples and initialises it;
 * the memory stays until exit (the suites keep their scans in statics, so it stays
 * reachable). Stops the run when memory runs out. */
/* The plane-like net x = c - 7.5, y = 6 - r (z = 0, or a smooth bump when `bumpy`),
 * s = c / 15, t = r / 12, in a freshly initialised mask. */
void test_plane_mask(fsp_mask *m, int bumpy);
void test_scan_alloc(fsp_scan *scan, int rows, int cols);
void test_params_alloc(fsp_params *params, int rows, int cols);

/* Where the shared development data is: $FSP_SHARED_DATA when set (NULL when that is no
 * folder), else "../shared/data" or "../../shared/data", or NULL when absent; a test that
 * needs it calls skip() with a message when NULL. */
const char *test_shared_data(void);

#endif
