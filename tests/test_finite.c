/* tests/test_finite.c — the tools' checks that what they write is finite
 * (tools/common/files.c: tool_save_scan, tool_save_mask and their checks): a nan or an inf
 * in each component in turn — x, y and z of a sample, x y z s t of a control point, each
 * of the cylinder's four values — is refused with a message naming it, and no file is
 * written; the finite values around it are accepted. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "testutil.h"
#include "files.h"

static char dir[64], path[128], err[512];

static int setup(void **state)
{
    (void)state;
    strcpy(dir, "/tmp/fsp-finite-XXXXXX");
    if (!mkdtemp(dir))
        return -1;
    snprintf(path, sizeof path, "%s/out", dir);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    remove(path);
    return rmdir(dir);
}

/* Runs save(obj, path) with stderr in err[]; returns its result. */
static int captured(int (*save)(const void *, const char *), const void *obj)
{
    char tmp[160];
    FILE *f;
    int saved = dup(2), r;
    size_t n;
    snprintf(tmp, sizeof tmp, "%s/stderr", dir);
    fflush(stderr);
    f = fopen(tmp, "w+");
    assert_non_null(f);
    dup2(fileno(f), 2);
    r = save(obj, path);
    fflush(stderr);
    dup2(saved, 2);
    close(saved);
    rewind(f);
    n = fread(err, 1, sizeof err - 1, f);
    err[n] = '\0';
    fclose(f);
    remove(tmp);
    return r;
}

static int save_scan(const void *o, const char *p) { return tool_save_scan(o, p); }
static int save_mask(const void *o, const char *p) { return tool_save_mask(o, p); }

static int exists(const char *p)
{
    return access(p, F_OK) == 0;
}

static void a_scan_with_a_nan_or_inf_in_x_y_or_z_is_refused_naming_it(void **state)
{
    static fsp_scan scan;
    static const char axis[] = "xyz";
    const double bad[2] = { NAN, INFINITY };
    int k, b, i = 1 * 4 + 2; /* sample row 1, col 2 */
    (void)state;
    test_scan_alloc(&scan, 3, 4);
    fsp_scan_reset(&scan, 3, 4);
    for (k = 0; k < 12; k++) {
        scan.xyz[k][0] = 0.01 * k, scan.xyz[k][1] = -0.02 * k, scan.xyz[k][2] = 0.1;
        scan.valid[k] = 1;
    }
    assert_int_equal(captured(save_scan, &scan), 0);
    assert_true(exists(path));
    remove(path);
    for (k = 0; k < 3; k++)
        for (b = 0; b < 2; b++) {
            char want[64];
            double keep = scan.xyz[i][k];
            scan.xyz[i][k] = b ? -bad[b] : bad[b];
            assert_int_equal(captured(save_scan, &scan), -1);
            snprintf(want, sizeof want, "sample row 1 col 2: %c = ", axis[k]);
            if (!strstr(err, want))
                fail_msg("want \"%s\" in: %s", want, err);
            assert_false(exists(path));
            /* an invalid sample is not written, so it may hold anything */
            scan.valid[i] = 0;
            assert_int_equal(captured(save_scan, &scan), 0);
            remove(path);
            scan.valid[i] = 1;
            scan.xyz[i][k] = keep;
        }
    /* the cylinder of a scanner's grid, each of its four values */
    scan.has_cylinder = 1;
    scan.cylinder[0] = 0.1, scan.cylinder[1] = -0.01, scan.cylinder[2] = -1.6, scan.cylinder[3] = 0.1;
    assert_int_equal(captured(save_scan, &scan), 0);
    remove(path);
    for (k = 0; k < 4; k++) {
        static const char *const cyl[4] = { "y0", "dy", "theta0", "dtheta" };
        char want[64];
        double keep = scan.cylinder[k];
        scan.cylinder[k] = NAN;
        assert_int_equal(captured(save_scan, &scan), -1);
        snprintf(want, sizeof want, "cylinder %s = ", cyl[k]);
        if (!strstr(err, want))
            fail_msg("want \"%s\" in: %s", want, err);
        assert_false(exists(path));
        scan.cylinder[k] = keep;
    }
}

static void a_mask_with_a_nan_or_inf_in_any_component_is_refused_naming_it(void **state)
{
    static fsp_mask m;
    static const char *const name[FSP_MASK_DIM] = { "x", "y", "z", "s", "t" };
    int k, b;
    (void)state;
    test_plane_mask(&m, 1);
    assert_int_equal(captured(save_mask, &m), 0);
    assert_true(exists(path));
    remove(path);
    for (k = 0; k < FSP_MASK_DIM; k++)
        for (b = 0; b < 2; b++) {
            char want[64];
            double keep = m.cp[12][15][k];
            m.cp[12][15][k] = b ? -INFINITY : NAN;
            assert_int_equal(captured(save_mask, &m), -1);
            snprintf(want, sizeof want, "control point 12 15: %s = ", name[k]);
            if (!strstr(err, want))
                fail_msg("want \"%s\" in: %s", want, err);
            assert_false(exists(path));
            m.cp[12][15][k] = keep;
        }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(a_scan_with_a_nan_or_inf_in_x_y_or_z_is_refused_naming_it, setup, teardown),
        cmocka_unit_test_setup_teardown(a_mask_with_a_nan_or_inf_in_any_component_is_refused_naming_it, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
