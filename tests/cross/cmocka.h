/* tests/cross/cmocka.h — the part of cmocka's interface the suites use, for the cross
 * builds of `make check-cross`, which run the core's suites under qemu-user: Debian has no
 * cmocka for those targets without multiarch. Not cmocka: a runner of its own with the
 * same calls and the same summary lines ("[  PASSED  ] N test(s)." and the FAILED and
 * SKIPPED ones tests/run.sh counts). A failed assertion or skip() leaves the test by
 * longjmp; the exit status is the number of failed tests. Header only (GCC: weak
 * definitions), so no library of its own is built. */
#ifndef FSP_CROSS_CMOCKA_H
#define FSP_CROSS_CMOCKA_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

typedef void (*CMUnitTestFunction)(void **state);
typedef int (*CMFixtureFunction)(void **state);

struct CMUnitTest {
    const char *name;
    CMUnitTestFunction test_func;
    CMFixtureFunction setup_func;
    CMFixtureFunction teardown_func;
    void *initial_state;
};

#define cmocka_unit_test(f) { #f, f, NULL, NULL, NULL }
#define cmocka_unit_test_setup_teardown(f, setup, teardown) { #f, f, setup, teardown, NULL }

/* The runner's state, one copy for the whole program (tests/util calls _fail too): weak
 * definitions in every file, which the linker merges. */
extern jmp_buf cross_jump;
extern int cross_outcome; /* 1 failed, 2 skipped */
extern void *cross_state;
__attribute__((weak)) jmp_buf cross_jump;
__attribute__((weak)) int cross_outcome;
__attribute__((weak)) void *cross_state;

#if defined(__GNUC__)
__attribute__((format(printf, 1, 2), unused))
#endif
static void print_message(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vprintf(fmt, ap);
    va_end(ap);
    fflush(stdout);
}

#if defined(__GNUC__)
__attribute__((format(printf, 1, 2), unused))
#endif
static void print_error(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
}

#if defined(__GNUC__)
__attribute__((noreturn, unused))
#endif
static void cross_fail(const char *file, int line, const char *what)
{
    printf("[  ERROR   ] --- %s\n[   LINE   ] --- %s:%d: error: Failure!\n", what, file, line);
    cross_outcome = 1;
    longjmp(cross_jump, 1);
}

#if defined(__GNUC__)
__attribute__((format(printf, 3, 4), noreturn, unused))
#endif
static void cross_fail_msg(const char *file, int line, const char *fmt, ...)
{
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    cross_fail(file, line, buf);
}

#define fail() cross_fail(__FILE__, __LINE__, "fail()")
#define _fail(file, line) cross_fail((file), (line), "failure")
#define fail_msg(...) cross_fail_msg(__FILE__, __LINE__, __VA_ARGS__)
#define skip() (cross_outcome = 2, longjmp(cross_jump, 1))
#define assert_true(c) \
    ((c) ? (void)0 : cross_fail(__FILE__, __LINE__, #c " is false"))
#define assert_false(c) \
    (!(c) ? (void)0 : cross_fail(__FILE__, __LINE__, #c " is true"))
#define assert_non_null(p) \
    ((p) != NULL ? (void)0 : cross_fail(__FILE__, __LINE__, #p " is NULL"))
#define assert_null(p) \
    ((p) == NULL ? (void)0 : cross_fail(__FILE__, __LINE__, #p " is not NULL"))
#define assert_ptr_equal(a, b) \
    ((const void *)(a) == (const void *)(b) ? (void)0 : cross_fail(__FILE__, __LINE__, #a " != " #b))
#define assert_int_equal(a, b)                                                              \
    ((intmax_t)(a) == (intmax_t)(b)                                                         \
         ? (void)0                                                                          \
         : cross_fail_msg(__FILE__, __LINE__, "%jd != %jd (%s, %s)", (intmax_t)(a),         \
                          (intmax_t)(b), #a, #b))
#define assert_int_not_equal(a, b)                                                          \
    ((intmax_t)(a) != (intmax_t)(b)                                                         \
         ? (void)0                                                                          \
         : cross_fail_msg(__FILE__, __LINE__, "%jd == %jd (%s, %s)", (intmax_t)(a),         \
                          (intmax_t)(b), #a, #b))
#define assert_in_range(v, lo, hi)                                                          \
    ((intmax_t)(v) >= (intmax_t)(lo) && (intmax_t)(v) <= (intmax_t)(hi)                     \
         ? (void)0                                                                          \
         : cross_fail_msg(__FILE__, __LINE__, "%jd is not within %jd..%jd", (intmax_t)(v),  \
                          (intmax_t)(lo), (intmax_t)(hi)))
#define assert_string_equal(a, b)                                                           \
    (strcmp((a), (b)) == 0 ? (void)0                                                        \
                           : cross_fail_msg(__FILE__, __LINE__, "\"%s\" != \"%s\"", (a), (b)))
#define assert_string_not_equal(a, b)                                                       \
    (strcmp((a), (b)) != 0 ? (void)0                                                        \
                           : cross_fail_msg(__FILE__, __LINE__, "\"%s\" == \"%s\"", (a), (b)))
#define assert_memory_equal(a, b, n) \
    (memcmp((a), (b), (n)) == 0 ? (void)0 : cross_fail(__FILE__, __LINE__, #a " and " #b " differ"))

#define cmocka_run_group_tests(tests, setup, teardown) \
    cross_run_group(tests, sizeof(tests) / sizeof((tests)[0]), setup, teardown)

/* One test, its setup and teardown; the outcome in cross_outcome. The longjmp lands here,
 * so the caller's counters are never clobbered; the state lives in static storage. */
static void cross_run_one(const struct CMUnitTest *t, void *group)
{
    cross_outcome = 0;
    cross_state = t->initial_state ? t->initial_state : group;
    if (t->setup_func && t->setup_func(&cross_state) != 0) {
        cross_outcome = 1;
        return;
    }
    if (setjmp(cross_jump) == 0)
        t->test_func(&cross_state);
    if (t->teardown_func && t->teardown_func(&cross_state) != 0 && cross_outcome == 0)
        cross_outcome = 1;
}

#if defined(__GNUC__)
__attribute__((unused))
#endif
static int cross_run_group(const struct CMUnitTest *tests, size_t n, CMFixtureFunction setup,
                           CMFixtureFunction teardown)
{
    size_t i;
    int passed = 0, failed = 0, skipped = 0;
    void *group = NULL;
    char failed_names[4096] = "", skipped_names[4096] = "";
    printf("[==========] Running %zu test(s).\n", n);
    if (setup && setup(&group) != 0) {
        printf("[  FAILED  ] the group's setup\n");
        return (int)n;
    }
    for (i = 0; i < n; i++) {
        printf("[ RUN      ] %s\n", tests[i].name);
        fflush(stdout);
        cross_run_one(&tests[i], group);
        if (cross_outcome == 0) {
            passed++;
            printf("[       OK ] %s\n", tests[i].name);
        } else if (cross_outcome == 2) {
            skipped++;
            printf("[  SKIPPED ] %s\n", tests[i].name);
            if (strlen(skipped_names) + strlen(tests[i].name) + 16 < sizeof skipped_names)
                strcat(strcat(strcat(skipped_names, "[  SKIPPED ] "), tests[i].name), "\n");
        } else {
            failed++;
            printf("[  FAILED  ] %s\n", tests[i].name);
            if (strlen(failed_names) + strlen(tests[i].name) + 16 < sizeof failed_names)
                strcat(strcat(strcat(failed_names, "[  FAILED  ] "), tests[i].name), "\n");
        }
        fflush(stdout);
    }
    if (teardown)
        teardown(&group);
    printf("[==========] %zu test(s) run.\n", n);
    printf("[  PASSED  ] %d test(s).\n", passed);
    if (skipped)
        printf("[  SKIPPED ] %d test(s), listed below:\n%s", skipped, skipped_names);
    if (failed)
        printf("[  FAILED  ] %d test(s), listed below:\n%s\n %d FAILED TEST(S)\n", failed, failed_names,
               failed);
    return failed;
}

#endif
